/* The LP model's dynamics against known answers: statics derived by hand in all four
 * hand/rotation cases; the mean power ratio of a running simulation equals the classical
 * worm efficiency (cos phi_n - mu tan lambda) / (cos phi_n + mu / tan lambda); mean bearing
 * forces equal the statics; energy is conserved without damping, friction, motor and load
 * (RK4 to its order, CVODE to its tolerance, also through contact loss); RK4 converges at
 * fourth order; the analytic Jacobian matches finite differences; RK4 at the paper's
 * beta = 5e-4 s and h = 1e-5 s is refused naming the worm torsion mode, with the largest
 * stable step of the RK4 region's closed form; CVODE and RK4 agree where both are stable. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const int HANDS[4] = {1, 1, -1, -1};
static const int ROTS[4] = {1, -1, 1, -1};
static char *tmp;
static char surface_path[GB_PATH_MAX];

/* A surface varying along the pitch (15 % first harmonic) and hardening with delta,
 * around the paper's operating compression of about 1.3 um. */
static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return 1;
    double P[12], D[5], K[60];
    for (int i = 0; i < 12; i++)
        P[i] = i / 12.0;
    for (int j = 0; j < 5; j++)
        D[j] = (j + 1) * 1e-6;
    for (int i = 0; i < 12; i++)
        for (int j = 0; j < 5; j++)
            K[i * 5 + j] = 1.5e8 * (1 + 0.15 * cos(2 * M_PI * P[i])) * (1 + 0.1 * j);
    gb_mesh_surface *s = gb_mesh_surface_create(P, 12, D, 5, K);
    if (s == NULL)
        return 1;
    snprintf(surface_path, sizeof surface_path, "%s", gb_test_path(tmp, "surface.csv"));
    int rc = gb_mesh_surface_write(s, surface_path);
    gb_mesh_surface_destroy(s);
    return rc != GB_OK;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static void params_constant(gb_params *p, int hand, int rot)
{
    gb_params_init(p);
    p->hand = hand;
    p->rotation = rot;
    p->mesh_constant_N_per_m = 2e8;
}

static void params_surface(gb_params *p, int hand, int rot)
{
    gb_params_init(p);
    p->hand = hand;
    p->rotation = rot;
    snprintf(p->mesh_surface, sizeof p->mesh_surface, "%s", surface_path);
}

static double classical_efficiency(double mu)
{
    double lam = atan(45.2 / 480.0), c = cos(20.0 * M_PI / 180.0);
    return (c - mu * tan(lam)) / (c + mu / tan(lam));
}

static void statics_match_hand_derivation(void **state)
{
    (void)state;
    for (int c = 0; c < 4; c++) {
        gb_params p;
        params_constant(&p, HANDS[c], ROTS[c]);
        double q[8], F, T;
        assert_int_equal(gb_statics(&p, q, &F, &T), GB_OK);
        double lam = atan(45.2 / 480.0), phi = 20.0 * M_PI / 180.0, mu = p.mu;
        double C1 = cos(phi) * sin(lam), C2 = cos(phi) * cos(lam), C3 = sin(phi);
        double ch = HANDS[c], cr = ROTS[c];
        /* gear torque balance: T_g = N R_g (C2 - mu sin(lambda)) */
        double N = 8.0 / (0.0452 * (C2 - mu * sin(lam)));
        assert_close(F, N, 0, 1e-12);
        /* input torque: N R_w (C1 + mu cos(lambda)), positive driving */
        assert_close(T, N * 0.016 * (C1 + mu * cos(lam)), 0, 1e-12);
        /* bearing force of the worm on its bearing = -(N n + mu N s); the gear's the
         * opposite (the mesh and friction forces are action and reaction) */
        double n[3] = {C1 * cr, -C2 * ch * cr, C3};
        double s[3] = {cr * cos(lam), cr * ch * sin(lam), 0};
        for (int i = 0; i < 3; i++) {
            double fw = -N * (n[i] + mu * s[i]);
            assert_close(1e8 * q[i], fw, 1e-9, 1e-11);
            assert_close(1e8 * q[4 + i], -fw, 1e-9, 1e-11);
        }
        /* worm torsion: the shaft twists by T / k_t against the rotation */
        assert_close(q[3], -cr * T / 5.5e5, 0, 1e-11);
        /* compression delta = N / k_m */
        gb_model *m = gb_model_create(&p);
        double v[8], d = 0;
        gb_model_mesh_vector(m, v);
        for (int i = 0; i < 8; i++)
            d += v[i] * q[i];
        assert_close(d, N / 2e8, 0, 1e-11);
        gb_model_destroy(m);
    }
    /* no load: nothing moves */
    gb_params p;
    params_constant(&p, 1, 1);
    p.gear_torque_Nm = 0;
    double q[8], F, T;
    assert_int_equal(gb_statics(&p, q, &F, &T), GB_OK);
    assert_close(F, 0, 0, 0);
    assert_close(T, 0, 0, 0);
    /* a load that drives the gear backwards opens the mesh: no equilibrium */
    p.gear_torque_Nm = -8;
    assert_int_equal(gb_statics(&p, q, &F, &T), GB_EDATA);
}

typedef struct power_acc {
    double torque, bearing[6];
    double fmin, fmax;
    size_t n;
} power_acc;

static int power_observer(const gb_model_state *s, void *user)
{
    power_acc *a = user;
    a->torque += s->input_torque;
    for (int i = 0; i < 3; i++) {
        a->bearing[i] += s->bearing_worm[i];
        a->bearing[3 + i] += s->bearing_gear[i];
    }
    if (s->mesh_force < a->fmin) a->fmin = s->mesh_force;
    if (s->mesh_force > a->fmax) a->fmax = s->mesh_force;
    a->n++;
    return 0;
}

static void mean_power_ratio_is_the_classical_efficiency(void **state)
{
    (void)state;
    for (int nf = 0; nf < 2; nf++) {
        for (int c = 0; c < 4; c++) {
            gb_params p;
            params_surface(&p, HANDS[c], ROTS[c]);
            p.normal_force = nf ? GB_NORMAL_ELASTIC : GB_NORMAL_TOTAL;
            p.duration_s = 0.25; /* 5 mesh periods at 1200 rpm */
            p.settle_s = 0.05;
            power_acc a = {.fmin = INFINITY, .fmax = -INFINITY};
            assert_int_equal(gb_simulate_observe(&p, power_observer, &a, NULL, NULL, NULL), GB_OK);
            assert_int_equal(a.n, 6400);
            double tq = a.torque / (double)a.n;
            double p_in = tq * p.worm_speed_rad_s, p_out = 8.0 * p.worm_speed_rad_s / 30.0;
            /* the stiffness varies by 15 %, so the run is not a static one: the force
             * fluctuates (little with the total normal force: docs/model.md) */
            assert_true(a.fmax - a.fmin > 1e-4);
            /* Exact in the mean with friction on the total normal force. On the elastic
             * part alone, friction misses the mean of the mesh's viscous force
             * beta k(p) v.w, which is not zero when k varies along the pitch. */
            assert_close(p_out / p_in, classical_efficiency(0.05), nf ? 3e-5 : 2e-8, 0);
            assert_close(classical_efficiency(0.05), 0.6358, 5e-5, 0);
            /* mean bearing forces are the statics (k_m averaged over the pitch) */
            double q[8];
            assert_int_equal(gb_statics(&p, q, NULL, NULL), GB_OK);
            for (int i = 0; i < 3; i++) {
                assert_close(a.bearing[i] / (double)a.n, 1e8 * q[i], 1e-3, 1e-5);
                assert_close(a.bearing[3 + i] / (double)a.n, 1e8 * q[4 + i], 1e-3, 1e-5);
            }
        }
    }
    /* without friction the gear is lossless */
    gb_params p;
    params_surface(&p, 1, 1);
    p.mu = 0;
    p.duration_s = 0.25;
    p.settle_s = 0.05;
    power_acc a = {.fmin = INFINITY, .fmax = -INFINITY};
    assert_int_equal(gb_simulate_observe(&p, power_observer, &a, NULL, NULL, NULL), GB_OK);
    assert_close(8.0 / 30.0 / (a.torque / (double)a.n), 1.0, 2e-6, 0);
}

/* Free vibration about the loaded statics: no motor (speed 0), no damping, no friction;
 * the constant load is conservative and is in the energy. */
static void free_params(gb_params *p)
{
    params_constant(p, 1, 1);
    p->worm_speed_rad_s = 0;
    p->alpha_per_s = 0;
    p->beta_s = 0;
    p->mu = 0;
}

static void perturbed_state(const gb_model *m, double y[16])
{
    double q[8];
    assert_int_equal(gb_model_statics(m, q, NULL, NULL), GB_OK);
    memset(y, 0, 16 * sizeof *y);
    static const double du[8] = {3e-8, -2e-8, 1e-8, 2e-6, -1e-8, 2e-8, 1.5e-8, -4e-6};
    for (int i = 0; i < 8; i++)
        y[i] = q[i] + du[i];
    y[8 + 3] = 0.05; /* rad/s */
}

static double energy_drift(const gb_model *m, gb_integrator_kind kind, double h, double T)
{
    gb_stepper_options opt = {.integrator = kind, .step_s = h, .rtol = 1e-11, .atol = 1e-20};
    gb_stepper *st = gb_stepper_create(m, &opt);
    assert_non_null(st);
    double y0[16], y[16], ys[16] = {0};
    perturbed_state(m, y0);
    memcpy(ys, y0, 8 * sizeof *ys);
    assert_int_equal(gb_model_statics(m, ys, NULL, NULL), GB_OK);
    double e_static = gb_model_energy(m, 0, ys);
    double e0 = gb_model_energy(m, 0, y0);
    assert_int_equal(gb_stepper_reset(st, 0, y0), GB_OK);
    double worst = 0;
    for (int k = 1; k <= 10; k++) {
        assert_int_equal(gb_stepper_advance(st, T * k / 10, y), GB_OK);
        double e = fabs(gb_model_energy(m, T * k / 10, y) - e0) / (e0 - e_static);
        if (e > worst)
            worst = e;
    }
    gb_stepper_destroy(st);
    return worst;
}

static void energy_is_conserved_without_dissipation(void **state)
{
    (void)state;
    gb_params p;
    free_params(&p);
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    double T = 0.01;
    double e1 = energy_drift(m, GB_INTEGRATOR_RK4, 2e-6, T);
    double e2 = energy_drift(m, GB_INTEGRATOR_RK4, 1e-6, T);
    /* RK4's amplification on the imaginary axis is 1 - (w h)^6 / 144: the energy error
     * over a fixed time falls as h^5 (at least h^4, the order of the method) */
    assert_true(e2 < 1e-4);
    assert_true(e1 / e2 > 16.0);
    assert_true(e1 / e2 < 40.0);
    double ec = energy_drift(m, GB_INTEGRATOR_CVODE, 0, T);
    assert_true(ec < 1e-6);
    gb_model_destroy(m);
}

/* The teeth pressed together by 1 um and released separate, and the gear flies off
 * with the energy kept, on both implicit integrators (CVODE's BDF, radau5). */
static void energy_is_conserved_through_contact_loss(void **state)
{
    (void)state;
    const gb_integrator_kind kinds[2] = { GB_INTEGRATOR_CVODE, GB_INTEGRATOR_RADAU5 };
    for (int c = 0; c < 2; c++) {
        gb_params p;
        free_params(&p);
        p.gear_torque_Nm = 0;
        gb_model *m = gb_model_create(&p);
        assert_non_null(m);
        gb_stepper_options opt = {.integrator = kinds[c], .rtol = 1e-10, .atol = 1e-20};
        gb_stepper *st = gb_stepper_create(m, &opt);
        assert_non_null(st);
        double y[16] = {0};
        y[7] = 1e-6 / (0.0452 * 0.9355);
        double v[8];
        gb_model_mesh_vector(m, v);
        double d0 = 0;
        for (int i = 0; i < 8; i++)
            d0 += v[i] * y[i];
        assert_true(d0 > 0);
        double e0 = gb_model_energy(m, 0, y);
        assert_int_equal(gb_stepper_reset(st, 0, y), GB_OK);
        int separated = 0;
        for (int k = 1; k <= 200; k++) {
            assert_int_equal(gb_stepper_advance(st, 1e-5 * k, y), GB_OK);
            double d = 0;
            for (int i = 0; i < 8; i++)
                d += v[i] * y[i];
            separated |= d < 0;
            assert_close(gb_model_energy(m, 1e-5 * k, y), e0, 0, 1e-6);
        }
        assert_true(separated);
        gb_stepper_destroy(st);
        gb_model_destroy(m);
    }
}

static void rk4_converges_at_fourth_order(void **state)
{
    (void)state;
    gb_params p;
    params_constant(&p, 1, -1);
    p.beta_s = 1e-6; /* stable at these steps */
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    double y0[16];
    perturbed_state(m, y0);
    const double T = 0.004, hs[3] = {2e-6, 1e-6, 1.25e-7};
    double out[3][16];
    for (int k = 0; k < 3; k++) {
        gb_stepper_options opt = {.integrator = GB_INTEGRATOR_RK4, .step_s = hs[k]};
        gb_stepper *st = gb_stepper_create(m, &opt);
        assert_non_null(st);
        assert_int_equal(gb_stepper_reset(st, 0, y0), GB_OK);
        assert_int_equal(gb_stepper_advance(st, T, out[k]), GB_OK);
        long steps;
        gb_stepper_stats(st, &steps, NULL);
        assert_int_equal(steps, (long)llround(T / hs[k]));
        gb_stepper_destroy(st);
    }
    /* error on the worm angle vibration (the fastest DOF) against the fine solution */
    double e1 = fabs(out[0][3] - out[2][3]), e2 = fabs(out[1][3] - out[2][3]);
    assert_true(e2 > 0);
    double ratio = e1 / e2;
    if (!(ratio > 13.0 && ratio < 19.0))
        fail_msg("error ratio %g (e1 %g, e2 %g) is not ~16", ratio, e1, e2);
    gb_model_destroy(m);
}

static void jacobian_matches_finite_differences(void **state)
{
    (void)state;
    for (int nf = 0; nf < 2; nf++) {
        gb_params p;
        params_surface(&p, -1, 1);
        p.normal_force = nf ? GB_NORMAL_ELASTIC : GB_NORMAL_TOTAL;
        p.beta_s = 2e-5;
        gb_model *m = gb_model_create(&p);
        assert_non_null(m);
        double y[16];
        perturbed_state(m, y);
        for (int i = 0; i < 8; i++)
            y[8 + i] = (i == 3 || i == 7) ? 0.3 : 1e-4 * (i + 1);
        double t = 0.0123, J[256], dfdt[16];
        assert_int_equal(gb_model_jacobian(t, y, J, dfdt, m), GB_OK);
        for (int j = 0; j <= 16; j++) {
            double yp[16], ym[16], fp[16], fm[16], h;
            memcpy(yp, y, sizeof yp);
            memcpy(ym, y, sizeof ym);
            double tp = t, tm = t;
            if (j < 16) {
                h = (j < 8 ? 1e-10 : 1e-6) * (j % 8 == 3 || j % 8 == 7 ? 10 : 1);
                yp[j] += h;
                ym[j] -= h;
            } else {
                h = 1e-7;
                tp += h;
                tm -= h;
            }
            gb_model_rhs(tp, yp, fp, m);
            gb_model_rhs(tm, ym, fm, m);
            double norm = 0;
            for (int i = 0; i < 16; i++) {
                double a = j < 16 ? J[i * 16 + j] : dfdt[i];
                norm = fmax(norm, fabs(a));
            }
            for (int i = 0; i < 16; i++) {
                double fd = (fp[i] - fm[i]) / (2 * h);
                double a = j < 16 ? J[i * 16 + j] : dfdt[i];
                assert_close(a, fd, 1e-6 * norm + 1e-12, 1e-5);
            }
        }
        gb_model_destroy(m);
    }
}

static void rk4_at_the_papers_beta_is_refused(void **state)
{
    (void)state;
    gb_params p;
    params_constant(&p, 1, 1);
    p.integrator = GB_INTEGRATOR_RK4;
    p.step_s = 1e-5;
    double hmax;
    char msg[512];
    assert_int_equal(gb_rk4_check(&p, 1e-5, &hmax, msg, sizeof msg), GB_EUNSTABLE);
    assert_int_equal(gb_error_code(), GB_EUNSTABLE);
    assert_string_equal(msg, gb_error_message());
    assert_non_null(strstr(msg, "theta_w mode at 15"));
    assert_non_null(strstr(msg, " Hz"));
    assert_non_null(strstr(msg, "cvode"));
    assert_true(hmax > 5e-7 && hmax < 7e-7);
    /* ... and the simulation refuses too, before integrating anything */
    power_acc a = {0};
    assert_int_equal(gb_simulate_observe(&p, power_observer, &a, NULL, NULL, NULL), GB_EUNSTABLE);
    assert_int_equal(a.n, 0);
    gb_model *m = gb_model_create(&p);
    gb_stepper_options opt;
    gb_stepper_options_from_params(&opt, &p);
    assert_null(gb_stepper_create(m, &opt));
    assert_int_equal(gb_error_code(), GB_EUNSTABLE);
    gb_model_destroy(m);
    /* with beta = 1e-5 s the paper's step is stable */
    p.beta_s = 1e-5;
    assert_int_equal(gb_rk4_check(&p, 1e-5, &hmax, NULL, 0), GB_OK);
    assert_true(hmax > 1e-5);
}

/* The real-axis limit of RK4: R(-x) = 1 - x + x^2/2 - x^3/6 + x^4/24 comes back up to 1. */
static double rk4_real_limit(void)
{
    double lo = 2, hi = 3;
    for (int i = 0; i < 100; i++) {
        double x = 0.5 * (lo + hi);
        double r = 1 - x + x * x / 2 - x * x * x / 6 + x * x * x * x / 24;
        if (r < 1)
            lo = x;
        else
            hi = x;
    }
    return lo;
}

static void largest_stable_step_matches_closed_forms(void **state)
{
    (void)state;
    /* Without friction Rayleigh damping is classical: the highest mode's fast real
     * eigenvalue -omega (zeta + sqrt(zeta^2 - 1)) limits the step to 2.7853 / |lambda|. */
    gb_params p;
    params_constant(&p, 1, 1);
    p.mu = 0;
    gb_mode modes[8];
    size_t n;
    assert_int_equal(gb_modes(&p, modes, &n), GB_OK);
    double hmin = INFINITY;
    for (size_t i = 0; i < n; i++) {
        double om = 2 * M_PI * modes[i].frequency_hz, z = modes[i].damping_ratio;
        if (z > 1) {
            double h = rk4_real_limit() / (om * (z + sqrt(z * z - 1)));
            if (h < hmin)
                hmin = h;
        }
    }
    assert_close(rk4_real_limit(), 2.785293563, 1e-9, 0);
    double hmax;
    assert_int_equal(gb_rk4_check(&p, 1e-9, &hmax, NULL, 0), GB_OK);
    assert_close(hmax, hmin, 0, 1e-6);
    /* undamped: eigenvalues i omega, the limit is 2 sqrt(2) / omega_max */
    p.alpha_per_s = 0;
    p.beta_s = 0;
    assert_int_equal(gb_modes(&p, modes, &n), GB_OK);
    assert_int_equal(gb_rk4_check(&p, 1e-9, &hmax, NULL, 0), GB_OK);
    assert_close(hmax, 2 * sqrt(2) / (2 * M_PI * modes[7].frequency_hz), 0, 1e-6);
    assert_int_equal(gb_rk4_check(&p, hmax * 1.001, NULL, NULL, 0), GB_EUNSTABLE);
    assert_int_equal(gb_rk4_check(&p, -1, NULL, NULL, 0), GB_EINVAL);
}

typedef struct dft_acc {
    double f;
    double complex c;
    size_t n;
} dft_acc;

static int dft_observer(const gb_model_state *s, void *user)
{
    dft_acc *a = user;
    a->c += s->bearing_gear[1] * cexp(-I * 2 * M_PI * a->f * s->t);
    a->n++;
    return 0;
}

static void cvode_and_rk4_agree(void **state)
{
    (void)state;
    double amp[2];
    for (int k = 0; k < 2; k++) {
        gb_params p;
        params_surface(&p, 1, 1);
        p.beta_s = 1e-5;
        p.duration_s = 0.25;
        p.settle_s = 0.05;
        p.integrator = k ? GB_INTEGRATOR_RK4 : GB_INTEGRATOR_CVODE;
        p.step_s = 1e-5;
        dft_acc a = {.f = 20.0};
        assert_int_equal(gb_simulate_observe(&p, dft_observer, &a, NULL, NULL, NULL), GB_OK);
        amp[k] = 2 * cabs(a.c) / (double)a.n;
    }
    /* the mesh-order ripple of the gear's y bearing force is ~1e-3 N on ~170 N */
    assert_true(amp[0] > 1e-4);
    assert_close(amp[1], amp[0], 0, 2e-3);
}

static int stop_observer(const gb_model_state *s, void *user)
{
    (void)s;
    return ++*(int *)user >= 10;
}

static int cancel_progress(double f, void *user)
{
    (void)user;
    return f > 0.5;
}

static void observer_and_progress_can_stop(void **state)
{
    (void)state;
    gb_params p;
    params_constant(&p, 1, 1);
    p.duration_s = 0.01;
    int count = 0;
    assert_int_equal(gb_simulate_observe(&p, stop_observer, &count, NULL, NULL, NULL), GB_ECANCELLED);
    assert_int_equal(count, 10);
    gb_recording *rec = (gb_recording *)&p;
    assert_int_equal(gb_simulate_observe(&p, NULL, NULL, &rec, cancel_progress, NULL), GB_ECANCELLED);
    assert_null(rec);
    assert_non_null(strstr(gb_error_message(), "cancelled"));
}

static void observer_sees_consistent_forces(void **state)
{
    (void)state;
    /* M q'' = external - mesh - viscous - friction - bearing, at every sample */
    gb_params p;
    params_surface(&p, -1, -1);
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    double y[16], M[64];
    perturbed_state(m, y);
    gb_model_mass(m, M);
    gb_model_state s;
    assert_int_equal(gb_model_evaluate(m, 0.0137, y, &s), GB_OK);
    for (int i = 0; i < 8; i++) {
        double lhs = M[i * 8 + i] * s.qddot[i];
        double rhs = s.external[i] - s.mesh[i] - s.viscous[i] - s.friction[i] - s.bearing[i];
        assert_close(lhs, rhs, 1e-12, 1e-12);
    }
    assert_close(s.q[3], y[3] + ROTS[3] * p.worm_speed_rad_s * 0.0137, 1e-12, 0);
    double v[8], t[8];
    gb_model_mesh_vector(m, v);
    gb_model_friction_vector(m, t);
    for (int i = 0; i < 8; i++) {
        assert_close(s.mesh[i], s.k_mesh * s.delta * v[i], 1e-12, 1e-12);
        assert_close(s.friction[i], p.mu * s.normal_force * t[i], 1e-12, 1e-12);
    }
    assert_true(s.delta > 0 && s.k_mesh > 0);
    gb_model_destroy(m);
}

typedef struct speed_acc {
    double f;
    double complex c;
    double mean;
    size_t n;
} speed_acc;

static int speed_observer(const gb_model_state *s, void *user)
{
    speed_acc *a = user;
    a->c += s->qdot[3] * cexp(-I * 2 * M_PI * a->f * s->t);
    a->mean += s->qdot[3];
    a->n++;
    return 0;
}

static void motor_speed_ripple_drives_the_worm(void **state)
{
    (void)state;
    /* The shaft (15 kHz) is stiff at 7 Hz and 40 Hz: the worm follows the motor speed
     * speed (1 + a cos(w_r t)), amplitude a speed, to well within 1e-3. */
    for (int k = 0; k < 2; k++) {
        gb_params p;
        params_constant(&p, 1, -1);
        p.duration_s = 1.0;
        p.settle_s = 0.05;
        assert_int_equal(gb_params_set(&p, "operation.speed_ripple_pct=1"), GB_OK);
        assert_int_equal(gb_params_set(&p, k ? "operation.speed_ripple_order=2"
                                             : "operation.speed_ripple_hz=7"), GB_OK);
        speed_acc a = {.f = k ? 40.0 : 7.0};
        assert_int_equal(gb_simulate_observe(&p, speed_observer, &a, NULL, NULL, NULL), GB_OK);
        double speed = p.worm_speed_rad_s;
        assert_close(2 * cabs(a.c) / (double)a.n, 0.01 * speed, 0, 1e-3);
        assert_close(a.mean / (double)a.n, -speed, 0, 1e-6); /* CCW: Omega = -speed */
    }
    /* refused combinations */
    gb_params p;
    params_constant(&p, 1, 1);
    assert_int_equal(gb_params_set(&p, "operation.speed_ripple_pct=1"), GB_OK);
    assert_int_equal(gb_params_validate(&p), GB_ECONFIG); /* no frequency */
    assert_int_equal(gb_params_set(&p, "operation.speed_ripple_hz=7"), GB_OK);
    assert_int_equal(gb_params_validate(&p), GB_OK);
    assert_int_equal(gb_params_set(&p, "operation.speed_ripple_order=1"), GB_OK);
    assert_int_equal(gb_params_validate(&p), GB_ECONFIG); /* both */
    assert_int_equal(gb_params_set(&p, "operation.speed_ripple_order=0"), GB_OK);
    /* beyond its range [0, 50] %: refused when read, and by the validation */
    assert_int_equal(gb_params_set(&p, "operation.speed_ripple_pct=60"), GB_ECONFIG);
    p.speed_ripple_fraction = 0.6;
    assert_int_equal(gb_params_validate(&p), GB_ECONFIG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(statics_match_hand_derivation),
        cmocka_unit_test(mean_power_ratio_is_the_classical_efficiency),
        cmocka_unit_test(energy_is_conserved_without_dissipation),
        cmocka_unit_test(energy_is_conserved_through_contact_loss),
        cmocka_unit_test(rk4_converges_at_fourth_order),
        cmocka_unit_test(jacobian_matches_finite_differences),
        cmocka_unit_test(rk4_at_the_papers_beta_is_refused),
        cmocka_unit_test(largest_stable_step_matches_closed_forms),
        cmocka_unit_test(cvode_and_rk4_agree),
        cmocka_unit_test(observer_and_progress_can_stop),
        cmocka_unit_test(observer_sees_consistent_forces),
        cmocka_unit_test(motor_speed_ripple_drives_the_worm),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
