/* The 8-DOF worm gear LP model (paper Eqs. 1-18 as corrected by docs/model.md): the
 * geometry (mesh normal n of Eq. 6 for all four hand/rotation cases, lead angle from
 * the radii), M, K = k_m v v^T + supports (Eqs. 3, 7-11), friction f_f = mu N t
 * (Eqs. 13-18 with the z column and C_R restored), Rayleigh damping on the vibration
 * only, and the first-order right-hand side with its analytic Jacobian. */
#include "model/model_internal.h"
#include "gearbench/geometry.h"

#include "gearbench/error.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const gb_model_dof_names[GB_NDOF] = {"x_w", "y_w", "z_w", "theta_w",
                                                 "x_g", "y_g", "z_g", "theta_g"};

/* The laws of p read into m, and the operating point at the simulation's start (law
 * time -settle_s) put into m's parameters and the quantities derived from them. */
static int model_laws(gb_model *m)
{
    const gb_params *p = &m->p;
    /* law time 0 is the first recorded sample: the settling's whole samples */
    m->law_t0 = (double)llround(p->settle_s * p->sample_rate_Hz) / p->sample_rate_Hz;
    if (p->speed_profile[0] != '\0') {
        if ((m->speed_law = gb_law_create(GB_LAW_SPEED, p->speed_profile)) == NULL)
            return gb_error_prefix("operation.speed_profile: ");
        m->p.worm_speed_rad_s = gb_law_value(m->speed_law, -m->law_t0) * 2.0 * M_PI / 60.0;
        m->omega_w = m->cr * m->p.worm_speed_rad_s;
        m->omega_g = m->ripple_g * m->omega_w;
        m->dp_dt = (double)p->worm_starts * m->p.worm_speed_rad_s / (2.0 * M_PI);
    }
    if (p->torque_profile[0] != '\0') {
        if ((m->torque_law = gb_law_create(GB_LAW_TORQUE, p->torque_profile)) == NULL)
            return gb_error_prefix("operation.torque_profile: ");
        m->p.gear_torque_Nm = gb_law_value(m->torque_law, -m->law_t0);
        m->ext[7] = m->ch * m->cr * m->p.gear_torque_Nm;
    }
    return GB_OK;
}

gb_model *gb_model_create(const gb_params *p)
{
    if (p == NULL) {
        gb_error_set(GB_EINVAL, "no parameters");
        return NULL;
    }
    if (gb_params_validate(p) != GB_OK)
        return NULL;
    gb_model *m = calloc(1, sizeof *m);
    if (m == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    m->p = *p;
    m->ch = p->hand;
    m->cr = p->rotation;
    /* docs/model.md: a lead angle inconsistent with the radii makes the rigid motion compress
     * the mesh, so lambda always comes from the radii. */
    m->lambda = gb_worm_lead_angle(p->worm_starts, p->gear_teeth, p->worm_radius_m, p->gear_radius_m);
    double phi = p->pressure_angle_rad;
    m->c1 = cos(phi) * sin(m->lambda);
    m->c2 = cos(phi) * cos(m->lambda);
    m->c3 = sin(phi);
    double ch = m->ch, cr = m->cr, rw = p->worm_radius_m, rg = p->gear_radius_m;
    double n[3] = {m->c1 * cr, -m->c2 * ch * cr, m->c3};
    double s[3] = {cr * cos(m->lambda), cr * ch * sin(m->lambda), 0.0};
    for (int i = 0; i < 3; i++) {
        m->v[i] = n[i];
        m->v[4 + i] = -n[i];
        m->t[i] = s[i];
        m->t[4 + i] = -s[i];
    }
    m->v[3] = rw * n[0];
    m->v[7] = -rg * n[1];
    m->t[3] = rw * s[0];
    m->t[7] = -rg * s[1];
    for (int i = 0; i < 3; i++) {
        m->mass[i] = p->worm_mass_kg;
        m->mass[4 + i] = p->gear_mass_kg;
        m->ks[i] = isnan(p->bearing_worm_N_per_m[i]) ? p->bearing_N_per_m : p->bearing_worm_N_per_m[i];
        m->ks[4 + i] = isnan(p->bearing_gear_N_per_m[i]) ? p->bearing_N_per_m : p->bearing_gear_N_per_m[i];
    }
    m->mass[3] = p->worm_inertia_kgm2;
    m->mass[7] = p->gear_inertia_kgm2;
    m->ks[3] = p->shaft_torsional_Nm_per_rad;
    m->ks[7] = 0.0;
    m->omega_w = cr * p->worm_speed_rad_s;
    /* v . q_nominal = 0: R_w n_x Omega - R_g n_y Omega_g = 0. */
    m->omega_g = rw * n[0] * m->omega_w / (rg * n[1]);
    m->ripple_g = rw * n[0] / (rg * n[1]);   /* Omega_g / Omega, for the ripple */
    /* The load acts on the gear against its rotation, whose sign is that of Omega_g
     * (-C_H C_R), also when the speed is zero. */
    memset(m->ext, 0, sizeof m->ext);
    m->ext[7] = ch * cr * p->gear_torque_Nm;
    m->pz = (double)p->worm_starts * cr / (2.0 * M_PI);
    m->dp_dt = (double)p->worm_starts * p->worm_speed_rad_s / (2.0 * M_PI);
    if (p->mesh_constant_N_per_m > 0.0) {
        m->k_const = p->mesh_constant_N_per_m * p->mesh_scale;
    } else {
        m->surf = gb_mesh_surface_load(p->mesh_surface);
        if (m->surf == NULL) {
            gb_error_prefix("stiffness.mesh_surface: ");
            free(m);
            return NULL;
        }
    }
    if (p->speed_profile[0] != '\0' || p->torque_profile[0] != '\0') {
        if (model_laws(m) != GB_OK) {
            gb_model_destroy(m);
            return NULL;
        }
    }
    return m;
}

void gb_model_destroy(gb_model *m)
{
    if (m == NULL)
        return;
    gb_mesh_surface_destroy(m->surf);
    gb_law_destroy(m->speed_law);
    gb_law_destroy(m->torque_law);
    free(m);
}

const gb_law *gb_model_speed_law(const gb_model *m)
{
    return m->speed_law;
}

const gb_law *gb_model_torque_law(const gb_model *m)
{
    return m->torque_law;
}

int gb_model_speed_law_at(const gb_model *m, double t, double r[3])
{
    if (m->speed_law == NULL)
        return 0;
    const double tl = t - m->law_t0, k = 2.0 * M_PI / 60.0;
    r[0] = k * gb_law_integral(m->speed_law, -m->law_t0, tl);
    r[1] = k * gb_law_value(m->speed_law, tl);
    r[2] = k * gb_law_slope(m->speed_law, tl);
    return 1;
}

double gb_model_motor_angle(const gb_model *m, double t, double *speed, double *accel)
{
    double r[3] = {m->p.worm_speed_rad_s * t, m->p.worm_speed_rad_s, 0.0};
    gb_model_speed_law_at(m, t, r);
    if (speed) *speed = r[1];
    if (accel) *accel = r[2];
    return r[0];
}

const gb_params *gb_model_params(const gb_model *m)
{
    return &m->p;
}

double gb_model_lead_angle(const gb_model *m)
{
    return m->lambda;
}

void gb_model_coefficients(const gb_model *m, double *c1, double *c2, double *c3, int *c_h,
                           int *c_r)
{
    if (c1) *c1 = m->c1;
    if (c2) *c2 = m->c2;
    if (c3) *c3 = m->c3;
    if (c_h) *c_h = m->ch;
    if (c_r) *c_r = m->cr;
}

void gb_model_mesh_vector(const gb_model *m, double v[GB_NDOF])
{
    memcpy(v, m->v, sizeof m->v);
}

void gb_model_friction_vector(const gb_model *m, double t[GB_NDOF])
{
    memcpy(t, m->t, sizeof m->t);
}

void gb_model_nominal_speeds(const gb_model *m, double *omega_w, double *omega_g)
{
    if (omega_w) *omega_w = m->omega_w;
    if (omega_g) *omega_g = m->omega_g;
}

void gb_model_mass(const gb_model *m, double M[GB_NDOF * GB_NDOF])
{
    memset(M, 0, GB_NDOF * GB_NDOF * sizeof *M);
    for (int i = 0; i < GB_NDOF; i++)
        M[i * GB_NDOF + i] = m->mass[i];
}

void gb_model_mesh_stiffness(const gb_model *m, double k_mesh, double K[GB_NDOF * GB_NDOF])
{
    for (int i = 0; i < GB_NDOF; i++)
        for (int j = 0; j < GB_NDOF; j++)
            K[i * GB_NDOF + j] = k_mesh * (m->v[i] * m->v[j]); /* exactly symmetric */
}

void gb_model_stiffness(const gb_model *m, double k_mesh, double K[GB_NDOF * GB_NDOF])
{
    gb_model_mesh_stiffness(m, k_mesh, K);
    for (int i = 0; i < GB_NDOF; i++)
        K[i * GB_NDOF + i] += m->ks[i];
}

double gb_model_k_internal(const gb_model *m, double p, double delta, double *dk_dp,
                           double *dk_dd)
{
    if (m->surf == NULL) {
        if (dk_dp) *dk_dp = 0.0;
        if (dk_dd) *dk_dd = 0.0;
        return delta > 0.0 ? m->k_const : 0.0;
    }
    double kp = 0.0, kd = 0.0;
    /* the derivatives only when asked: the right-hand side does not need them */
    double k = gb_mesh_surface_eval(m->surf, p, delta, dk_dp ? &kp : NULL, dk_dd ? &kd : NULL);
    /* stiffness.mesh_scale (exact for the default 1: x * 1.0 == x) */
    const double s = m->p.mesh_scale;
    k *= s;
    kp *= s;
    kd *= s;
    if (!(delta > 0.0))
        k = kp = kd = 0.0;
    if (dk_dp) *dk_dp = kp;
    if (dk_dd) *dk_dd = kd;
    return k;
}

double gb_model_mesh_k(const gb_model *m, double p, double delta, double *dk_dp,
                       double *dk_ddelta)
{
    return gb_model_k_internal(m, p, delta, dk_dp, dk_ddelta);
}

double gb_model_pitch_fraction(const gb_model *m, double theta_w)
{
    double x = (double)m->p.worm_starts * m->cr * theta_w / (2.0 * M_PI);
    return x - floor(x);
}

/* Motor speed ripple (gb_params.speed_ripple_*): the motor angle, and with it the
 * nominal worm angle, is Omega t + C_R rho(t) with rho = (a speed / w_r) sin(w_r t);
 * the gear's nominal angle follows by Omega_g / Omega, so that v . q_nominal stays 0.
 * The vibration u is measured from this nominal motion, so the shaft twist is u_w as
 * without a ripple (and stays small: CVODE's tolerances keep their meaning), and the
 * ripple enters as the nominal acceleration's inertial load. r[0..3] = rho and its
 * first three derivatives. Returns 0 (and touches nothing) without a ripple, so that
 * results stay bit-identical. */
static int motor_ripple(const gb_model *m, double t, double r[4])
{
    const gb_params *p = &m->p;
    double a = p->speed_ripple_fraction * p->worm_speed_rad_s;
    double wr = p->speed_ripple_order > 0.0 ? p->speed_ripple_order * p->worm_speed_rad_s
                                            : 2.0 * M_PI * p->speed_ripple_Hz;
    if (!(a > 0.0 && wr > 0.0))
        return 0;
    double sn = sin(wr * t), cs = cos(wr * t);
    r[0] = a / wr * sn;
    r[1] = a * cs;
    r[2] = -a * wr * sn;
    r[3] = -a * wr * wr * cs;
    return 1;
}

double gb_model_pitch_at(const gb_model *m, double t, double u_w)
{
    /* Z_w C_R (Omega t + C_R rho + u_w) / 2 pi, with C_R Omega = speed >= 0. */
    double r[4] = {0.0, 0.0, 0.0, 0.0};
    if (gb_model_speed_law_at(m, t, r)) {
        /* Z_w C_R (C_R phi(t) + u_w) / 2 pi with phi the law's motor angle */
        double x = (double)m->p.worm_starts * (r[0] + m->cr * u_w) / (2.0 * M_PI);
        return x - floor(x);
    }
    motor_ripple(m, t, r);
    double x = (double)m->p.worm_starts *
               (m->p.worm_speed_rad_s * t + r[0] + m->cr * u_w) / (2.0 * M_PI);
    return x - floor(x);
}

double gb_model_next_pitch_node(const gb_model *m, double t, double u_w)
{
    size_t np = 0;
    const double *pn = NULL;
    gb_mesh_surface_grid(m->surf, &np, NULL, &pn, NULL, NULL);
    double r[4];
    double speed = m->p.worm_speed_rad_s, scale = (double)m->p.worm_starts / (2.0 * M_PI);
    if (np < 2 || !(speed > 0.0) || m->speed_law != NULL || motor_ripple(m, t, r))
        return INFINITY;
    /* pitch count x(t) = scale (speed t + C_R u_w), as in gb_model_pitch_at */
    double x = scale * (speed * t + m->cr * u_w), fl = floor(x);
    /* a step that just ended on a node may see x a rounding below it: the next node
     * must lie at least 1e-6 / np of a pitch ahead, far below any step taken */
    double ahead = x + 1e-6 / (double)np;
    size_t i = 0, hi = np;   /* the first node above `ahead`: bisection (called per step) */
    while (i < hi) {
        size_t mid = i + (hi - i) / 2;
        if (fl + pn[mid] <= ahead)
            i = mid + 1;
        else
            hi = mid;
    }
    double node = i < np ? fl + pn[i] : fl + 1.0 + pn[0];
    if (node <= ahead)
        node = fl + 1.0 + pn[1];
    return (node / scale - m->cr * u_w) / speed;
}

void gb_model_core(const gb_model *m, double p, const double y[GB_NSTATE],
                   double dydt[GB_NSTATE], gb_model_state *s)
{
    const double *u = y, *w = y + GB_NDOF;
    double delta = 0.0, vw = 0.0;
    for (int i = 0; i < GB_NDOF; i++) {
        delta += m->v[i] * u[i];
        vw += m->v[i] * w[i];
    }
    double k = gb_model_k_internal(m, p, delta, NULL, NULL);
    double alpha = m->p.alpha_per_s, beta = m->p.beta_s;
    double fe = k * delta;          /* elastic mesh force */
    double fv = beta * k * vw;      /* the mesh's share of beta K w */
    double nf = m->p.normal_force == GB_NORMAL_ELASTIC ? fe : fe + fv;
    if (nf < 0.0)
        nf = 0.0; /* a contact pushes, never pulls: no negative friction load */
    double mu = m->p.mu;
    double acc[GB_NDOF];
    for (int i = 0; i < GB_NDOF; i++) {
        double mesh = fe * m->v[i];
        double visc = alpha * m->mass[i] * w[i] + fv * m->v[i];
        double fric = mu * nf * m->t[i];
        double bear = m->ks[i] * (u[i] + beta * w[i]);
        acc[i] = (m->ext[i] - mesh - visc - fric - bear) / m->mass[i];
        if (s != NULL) {
            s->mesh[i] = mesh;
            s->viscous[i] = visc;
            s->friction[i] = fric;
            s->bearing[i] = bear;
            s->external[i] = m->ext[i];
        }
    }
    if (dydt != NULL) {
        memcpy(dydt, w, GB_NDOF * sizeof *w);
        memcpy(dydt + GB_NDOF, acc, sizeof acc);
    }
    if (s != NULL) {
        memcpy(s->u, u, GB_NDOF * sizeof *u);
        memcpy(s->w, w, GB_NDOF * sizeof *w);
        memcpy(s->qddot, acc, sizeof acc);
        memcpy(s->q, u, GB_NDOF * sizeof *u);
        memcpy(s->qdot, w, GB_NDOF * sizeof *w);
        s->q[3] += m->omega_w * s->t;
        s->q[7] += m->omega_g * s->t;
        s->qdot[3] += m->omega_w;
        s->qdot[7] += m->omega_g;
        s->pitch_fraction = p;
        s->delta = delta;
        s->k_mesh = k;
        s->mesh_force = fe + fv;
        s->normal_force = nf;
        for (int j = 0; j < 3; j++) {
            s->bearing_worm[j] = s->bearing[j];
            s->bearing_gear[j] = s->bearing[4 + j];
        }
        s->input_torque = -m->cr * s->bearing[3];
    }
}

/* Under the laws: the nominal motion's acceleration as an inertial load on both
 * rotations (u is measured from the law's motion, as for the ripple), and the load
 * torque's change from the value the core applies (ext, the law's start value). */
static void law_loads(const gb_model *m, double t, double dydt[GB_NSTATE])
{
    double r[3];
    if (gb_model_speed_law_at(m, t, r)) {
        dydt[GB_NDOF + 3] -= m->cr * r[2];
        dydt[GB_NDOF + 7] -= m->cr * m->ripple_g * r[2];
    }
    if (m->torque_law != NULL) {
        double T = gb_law_value(m->torque_law, t - m->law_t0);
        dydt[GB_NDOF + 7] += (m->ch * m->cr * T - m->ext[7]) / m->mass[7];
    }
}

int gb_model_rhs(double t, const double y[GB_NSTATE], double dydt[GB_NSTATE], void *model)
{
    const gb_model *m = model;
    gb_model_core(m, gb_model_pitch_at(m, t, y[3]), y, dydt, NULL);
    double r[4];
    if (m->speed_law != NULL || m->torque_law != NULL) {
        law_loads(m, t, dydt);
        return GB_OK;
    }
    if (motor_ripple(m, t, r)) {
        /* u is measured from the rippling nominal motion: its acceleration is an inertial
         * load on both rotations */
        dydt[GB_NDOF + 3] -= m->cr * r[2];
        dydt[GB_NDOF + 7] -= m->cr * m->ripple_g * r[2];
    }
    return GB_OK;
}

/* The mesh's and friction's derivatives shared by the dense and the factored Jacobian:
 * the elastic force fe = k delta, the viscous fv = beta k v.w and the normal force's
 * gradients in u and w (zero while the normal force is inactive). */
typedef struct mesh_grad {
    double delta, vw, kp;
    int nactive;
    double dfe_du[GB_NDOF], dfv_du[GB_NDOF], dfv_dw[GB_NDOF], dn_du[GB_NDOF], dn_dw[GB_NDOF];
} mesh_grad;

static void mesh_gradients(const gb_model *m, double p, const double y[GB_NSTATE],
                           int force_contact, mesh_grad *g)
{
    const double *u = y, *w = y + GB_NDOF;
    double delta = 0.0, vw = 0.0;
    for (int i = 0; i < GB_NDOF; i++) {
        delta += m->v[i] * u[i];
        vw += m->v[i] * w[i];
    }
    double kp, kd;
    double dk_eval = (force_contact && !(delta > 0.0)) ? 1e-300 : delta;
    double k = gb_model_k_internal(m, p, dk_eval, &kp, &kd);
    double beta = m->p.beta_s;
    int elastic = m->p.normal_force == GB_NORMAL_ELASTIC;
    double fe = k * delta, fv = beta * k * vw;
    double nf = elastic ? fe : fe + fv;
    int nactive = nf > 0.0 || (force_contact && k > 0.0);
    for (int j = 0; j < GB_NDOF; j++) {
        double dk = kd * m->v[j] + (j == 3 ? kp * m->pz : 0.0);
        g->dfe_du[j] = k * m->v[j] + delta * dk;
        g->dfv_du[j] = beta * vw * dk;
        g->dfv_dw[j] = beta * k * m->v[j];
        g->dn_du[j] = nactive ? (elastic ? g->dfe_du[j] : g->dfe_du[j] + g->dfv_du[j]) : 0.0;
        g->dn_dw[j] = (nactive && !elastic) ? g->dfv_dw[j] : 0.0;
    }
    g->delta = delta;
    g->vw = vw;
    g->kp = kp;
    g->nactive = nactive;
}

void gb_model_jacobian_core(const gb_model *m, double p, const double y[GB_NSTATE],
                            double *dfdy, double *dfdt, int force_contact)
{
    mesh_grad g;
    mesh_gradients(m, p, y, force_contact, &g);
    double alpha = m->p.alpha_per_s, beta = m->p.beta_s, mu = m->p.mu;
    memset(dfdy, 0, GB_NSTATE * GB_NSTATE * sizeof *dfdy);
    for (int i = 0; i < GB_NDOF; i++) {
        dfdy[i * GB_NSTATE + GB_NDOF + i] = 1.0;
        double *row = dfdy + (GB_NDOF + i) * GB_NSTATE;
        double inv = 1.0 / m->mass[i];
        for (int j = 0; j < GB_NDOF; j++) {
            row[j] = -(m->v[i] * (g.dfe_du[j] + g.dfv_du[j]) + mu * m->t[i] * g.dn_du[j]) * inv;
            row[GB_NDOF + j] = -(m->v[i] * g.dfv_dw[j] + mu * m->t[i] * g.dn_dw[j]) * inv;
        }
        row[i] -= m->ks[i] * inv;
        row[GB_NDOF + i] -= (alpha * m->mass[i] + beta * m->ks[i]) * inv;
    }
    if (dfdt != NULL) {
        int elastic = m->p.normal_force == GB_NORMAL_ELASTIC;
        double dkdt = g.kp * m->dp_dt;
        double dfe = g.delta * dkdt, dfv = beta * g.vw * dkdt;
        double dn = g.nactive ? (elastic ? dfe : dfe + dfv) : 0.0;
        for (int i = 0; i < GB_NDOF; i++) {
            dfdt[i] = 0.0;
            dfdt[GB_NDOF + i] = -(m->v[i] * (dfe + dfv) + mu * m->t[i] * dn) / m->mass[i];
        }
    }
}

void gb_model_jacobian_factors(const gb_model *m, double p, const double y[GB_NSTATE],
                               gb_model_jac_factors *J)
{
    mesh_grad g;
    mesh_gradients(m, p, y, 0, &g);
    double alpha = m->p.alpha_per_s, beta = m->p.beta_s, mu = m->p.mu;
    for (int j = 0; j < GB_NDOF; j++) {
        double inv = 1.0 / m->mass[j];
        J->U[j][0] = m->v[j] * inv;
        J->U[j][1] = mu * m->t[j] * inv;
        J->P[j][0] = -(g.dfe_du[j] + g.dfv_du[j]);
        J->P[j][1] = -g.dn_du[j];
        J->Q[j][0] = -g.dfv_dw[j];
        J->Q[j][1] = -g.dn_dw[j];
        J->a[j] = -m->ks[j] * inv;
        J->b[j] = -(alpha * m->mass[j] + beta * m->ks[j]) * inv;
    }
}

int gb_model_jacobian(double t, const double y[GB_NSTATE], double *dfdy, double dfdt[GB_NSTATE],
                      void *model)
{
    const gb_model *m = model;
    gb_model_jacobian_core(m, gb_model_pitch_at(m, t, y[3]), y, dfdy, dfdt, 0);
    double r[4];
    if (dfdt != NULL && (m->speed_law != NULL || m->torque_law != NULL)) {
        /* the pitch runs at the law's speed; the nominal jerk is 0 between the law's
         * points (linear speed); the torque law's slope */
        if (gb_model_speed_law_at(m, t, r)) {
            double scale = r[1] / m->p.worm_speed_rad_s;
            for (int i = 0; i < GB_NSTATE; i++)
                dfdt[i] *= scale;
        }
        if (m->torque_law != NULL)
            dfdt[GB_NDOF + 7] +=
                m->ch * m->cr * gb_law_slope(m->torque_law, t - m->law_t0) / m->mass[7];
        return GB_OK;
    }
    if (dfdt != NULL && motor_ripple(m, t, r)) {
        /* the core's df/dt is (d f / d p) dp/dt at the nominal speed; the pitch now runs
         * at speed + r', and the nominal acceleration's derivative is the jerk */
        double scale = 1.0 + r[1] / m->p.worm_speed_rad_s;
        for (int i = 0; i < GB_NSTATE; i++)
            dfdt[i] *= scale;
        dfdt[GB_NDOF + 3] -= m->cr * r[3];
        dfdt[GB_NDOF + 7] -= m->cr * m->ripple_g * r[3];
    }
    return GB_OK;
}

int gb_model_evaluate(const gb_model *m, double t, const double y[GB_NSTATE], gb_model_state *s)
{
    s->t = t;
    gb_model_core(m, gb_model_pitch_at(m, t, y[3]), y, NULL, s);
    double r[4];
    if (m->speed_law != NULL || m->torque_law != NULL) {
        if (gb_model_speed_law_at(m, t, r)) {
            /* totals from the law's motion (not speed t) */
            s->q[3] = s->u[3] + m->cr * r[0];
            s->q[7] = s->u[7] + m->cr * m->ripple_g * r[0];
            s->qdot[3] = s->w[3] + m->cr * r[1];
            s->qdot[7] = s->w[7] + m->cr * m->ripple_g * r[1];
        }
        if (m->torque_law != NULL) {
            double ext = m->ch * m->cr * gb_law_value(m->torque_law, t - m->law_t0);
            s->qddot[7] += (ext - m->ext[7]) / m->mass[7];
            s->external[7] = ext;
        }
        return GB_OK;
    }
    if (motor_ripple(m, t, r)) {
        /* totals: the nominal motion carries the ripple. The core's qddot (forces / M)
         * is already the total acceleration: u'' is that less the nominal's */
        s->q[3] += m->cr * r[0];
        s->q[7] += m->cr * m->ripple_g * r[0];
        s->qdot[3] += m->cr * r[1];
        s->qdot[7] += m->cr * m->ripple_g * r[1];
    }
    return GB_OK;
}

/* Mesh potential: the integral of the secant force k(p, s) s over s in [0, delta]
 * at fixed p (composite Simpson on the surface; exact for a constant). */
static double mesh_potential(const gb_model *m, double p, double delta)
{
    if (!(delta > 0.0))
        return 0.0;
    if (m->surf == NULL)
        return 0.5 * m->k_const * delta * delta;
    enum { N = 400 };
    double h = delta / N, sum = 0.0;
    for (int i = 0; i <= N; i++) {
        double s = i * h;
        double f = s > 0.0 ? gb_model_k_internal(m, p, s, NULL, NULL) * s : 0.0;
        sum += f * (i == 0 || i == N ? 1.0 : (i % 2 ? 4.0 : 2.0));
    }
    return sum * h / 3.0;
}

double gb_model_energy(const gb_model *m, double t, const double y[GB_NSTATE])
{
    const double *u = y, *w = y + GB_NDOF;
    double e = 0.0, delta = 0.0;
    for (int i = 0; i < GB_NDOF; i++) {
        e += 0.5 * m->mass[i] * w[i] * w[i] + 0.5 * m->ks[i] * u[i] * u[i] - m->ext[i] * u[i];
        delta += m->v[i] * u[i];
    }
    return e + mesh_potential(m, gb_model_pitch_at(m, t, u[3]), delta);
}
