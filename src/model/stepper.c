/* Time integration of the LP model (docs/model.md, "Integrators"): SUNDIALS CVODE (BDF,
 * dense direct solver with the analytic Jacobian, interpolated output) and the paper's
 * fixed-step classical RK4, which is refused when its step is outside the stability
 * region of the linearised system. Both integrate the deviation z = y - y_ref from the
 * state given to gb_stepper_reset: the tolerances then apply to the vibration about
 * the operating point, whose bearing-force ripple is 1e-5 of the mean. */
#include "model/model_internal.h"
#include "model/radau5.h"

#include "gearbench/error.h"

#include <cvode/cvode.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

struct gb_stepper {
    const gb_model *m;
    gb_stepper_options opt;
    double t;
    double ref[GB_NSTATE];
    double z[GB_NSTATE];                      /* rk4 state (deviation) */
    double k1[GB_NSTATE], k2[GB_NSTATE], k3[GB_NSTATE], k4[GB_NSTATE], tmp[GB_NSTATE];
    double J[GB_NSTATE * GB_NSTATE];
    long steps, nfe;
    /* cvode */
    SUNContext ctx;
    N_Vector nz, natol;
    SUNMatrix A;
    SUNLinearSolver LS;
    void *cv;
    int cv_ready;
    char cv_msg[512];
    /* radau5 */
    gb_radau5 rad;
};

void gb_stepper_options_from_params(gb_stepper_options *opt, const gb_params *p)
{
    memset(opt, 0, sizeof *opt);
    opt->integrator = p->integrator;
    opt->step_s = p->step_s;
    opt->rtol = p->rtol;
    opt->atol = p->atol;
    opt->skip_rk4_check = 0;
}

/* radau5's first step guess (s); its controller cuts a bad guess tenfold per try. */
#define RADAU5_H0 1e-6

static int cv_rhs(sunrealtype t, N_Vector z, N_Vector zdot, void *user)
{
    gb_stepper *st = user;
    const double *zz = N_VGetArrayPointer(z);
    double y[GB_NSTATE];
    for (int i = 0; i < GB_NSTATE; i++)
        y[i] = st->ref[i] + zz[i];
    gb_model_rhs(t, y, N_VGetArrayPointer(zdot), (void *)st->m);
    return 0;
}

static int cv_jac(sunrealtype t, N_Vector z, N_Vector fz, SUNMatrix Jm, void *user,
                  N_Vector t1, N_Vector t2, N_Vector t3)
{
    gb_stepper *st = user;
    const double *zz = N_VGetArrayPointer(z);
    double y[GB_NSTATE];
    for (int i = 0; i < GB_NSTATE; i++)
        y[i] = st->ref[i] + zz[i];
    gb_model_jacobian(t, y, st->J, NULL, (void *)st->m);
    for (int j = 0; j < GB_NSTATE; j++) {
        sunrealtype *col = SUNDenseMatrix_Column(Jm, j);
        for (int i = 0; i < GB_NSTATE; i++)
            col[i] = st->J[i * GB_NSTATE + j];
    }
    return 0;
}

static int rad_rhs(double t, const double z[GB_NSTATE], double f[GB_NSTATE], void *user)
{
    gb_stepper *st = user;
    double y[GB_NSTATE];
    for (int i = 0; i < GB_NSTATE; i++)
        y[i] = st->ref[i] + z[i];
    gb_model_rhs(t, y, f, (void *)st->m);
    for (int i = 0; i < GB_NSTATE; i++)
        if (!isfinite(f[i]))
            return -1;
    return 0;
}

static int rad_jac(double t, const double z[GB_NSTATE], gb_model_jac_factors *J, void *user)
{
    gb_stepper *st = user;
    double y[GB_NSTATE];
    for (int i = 0; i < GB_NSTATE; i++)
        y[i] = st->ref[i] + z[i];
    gb_model_jacobian_factors(st->m, gb_model_pitch_at(st->m, t, y[3]), y, J);
    return 0;
}

/* CVODE would print its errors on stderr; the library never prints, so keep the
 * message for the GB_ESOLVER report instead. */
/* Steps one advance may take, whatever the integrator: about a minute of work. */
#define GB_STEPPER_MAX_STEPS 100000000L
/* The implicit integrators' cap between two output times (cvode, radau5: a step is a Newton iteration
 * with a dense 16 x 16 solve). Each cap is a setting's fault, so it is GB_ECONFIG
 * naming the settings: simulation.step_s for rk4, simulation.rtol/atol for the others. */
#define GB_IMPLICIT_MAX_STEPS 1000000L

static void cv_err(int code, const char *module, const char *function, char *msg, void *user)
{
    gb_stepper *st = user;
    snprintf(st->cv_msg, sizeof st->cv_msg, "%s: %s", function, msg);
}

gb_stepper *gb_stepper_create(const gb_model *m, const gb_stepper_options *opt)
{
    if (m == NULL || opt == NULL) {
        gb_error_set(GB_EINVAL, "stepper: no model or options");
        return NULL;
    }
    if (opt->integrator == GB_INTEGRATOR_RK4) {
        if (!(opt->step_s > 0.0) || !isfinite(opt->step_s)) {
            gb_error_set(GB_ECONFIG, "simulation.step_s must be positive for rk4 (got %g)",
                         opt->step_s);
            return NULL;
        }
        if (!opt->skip_rk4_check && gb_model_rk4_check(m, opt->step_s, NULL, NULL, 0) != GB_OK)
            return NULL;
    } else if (opt->integrator == GB_INTEGRATOR_CVODE || opt->integrator == GB_INTEGRATOR_RADAU5) {
        if (!(opt->rtol > 0.0) || !(opt->atol > 0.0)) {
            gb_error_set(GB_ECONFIG, "simulation.rtol and atol must be positive");
            return NULL;
        }
    } else {
        gb_error_set(GB_ECONFIG, "unknown integrator %d", (int)opt->integrator);
        return NULL;
    }
    gb_stepper *st = calloc(1, sizeof *st);
    if (st == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    st->m = m;
    st->opt = *opt;
    if (opt->integrator == GB_INTEGRATOR_RK4)
        return st;
    if (opt->integrator == GB_INTEGRATOR_RADAU5) {
        double atol[GB_NSTATE];
        for (int i = 0; i < GB_NDOF; i++) {
            atol[i] = opt->atol;
            atol[GB_NDOF + i] = opt->atol * m->p.sample_rate_Hz;   /* as for cvode */
        }
        gb_radau5_init(&st->rad, rad_rhs, rad_jac, st, opt->rtol, atol);
        return st;
    }

    if (SUNContext_Create(NULL, &st->ctx) != 0)
        goto fail;
    st->nz = N_VNew_Serial(GB_NSTATE, st->ctx);
    st->natol = N_VNew_Serial(GB_NSTATE, st->ctx);
    if (st->nz == NULL || st->natol == NULL)
        goto fail;
    double *at = N_VGetArrayPointer(st->natol);
    for (int i = 0; i < GB_NDOF; i++) {
        at[i] = opt->atol;
        /* velocities: a vibration at the output bandwidth moves ~ 2 pi f times faster */
        at[GB_NDOF + i] = opt->atol * m->p.sample_rate_Hz;
    }
    N_VConst(0.0, st->nz);
    st->cv = CVodeCreate(CV_BDF, st->ctx);
    if (st->cv == NULL)
        goto fail;
    CVodeSetErrHandlerFn(st->cv, cv_err, st);
    if (CVodeInit(st->cv, cv_rhs, 0.0, st->nz) != CV_SUCCESS)
        goto fail;
    if (CVodeSVtolerances(st->cv, opt->rtol, st->natol) != CV_SUCCESS)
        goto fail;
    CVodeSetUserData(st->cv, st);
    st->A = SUNDenseMatrix(GB_NSTATE, GB_NSTATE, st->ctx);
    if (st->A == NULL)
        goto fail;
    st->LS = SUNLinSol_Dense(st->nz, st->A, st->ctx);
    if (st->LS == NULL)
        goto fail;
    if (CVodeSetLinearSolver(st->cv, st->LS, st->A) != CV_SUCCESS)
        goto fail;
    if (CVodeSetJacFn(st->cv, cv_jac) != CV_SUCCESS)
        goto fail;
    CVodeSetMaxNumSteps(st->cv, GB_IMPLICIT_MAX_STEPS);
    return st;
fail:
    gb_error_set(GB_ESOLVER, "cannot set up CVODE%s%s", st->cv_msg[0] ? ": " : "", st->cv_msg);
    gb_stepper_destroy(st);
    return NULL;
}

void gb_stepper_destroy(gb_stepper *st)
{
    if (st == NULL)
        return;
    if (st->cv != NULL)
        CVodeFree(&st->cv);
    if (st->LS != NULL)
        SUNLinSolFree(st->LS);
    if (st->A != NULL)
        SUNMatDestroy(st->A);
    if (st->nz != NULL)
        N_VDestroy(st->nz);
    if (st->natol != NULL)
        N_VDestroy(st->natol);
    if (st->ctx != NULL)
        SUNContext_Free(&st->ctx);
    free(st);
}

int gb_stepper_reset(gb_stepper *st, double t0, const double y0[GB_NSTATE])
{
    for (int i = 0; i < GB_NSTATE; i++)
        if (!isfinite(y0[i]))
            return gb_error_set(GB_EINVAL, "stepper: initial state %d is not finite", i);
    memcpy(st->ref, y0, sizeof st->ref);
    memset(st->z, 0, sizeof st->z);
    st->t = t0;
    st->steps = st->nfe = 0;
    if (st->opt.integrator == GB_INTEGRATOR_RADAU5) {
        int rc = gb_radau5_reset(&st->rad, t0, st->z, RADAU5_H0);
        st->cv_ready = rc == GB_OK;
        return rc;
    }
    if (st->cv != NULL) {
        N_VConst(0.0, st->nz);
        if (CVodeReInit(st->cv, t0, st->nz) != CV_SUCCESS)
            return gb_error_set(GB_ESOLVER, "CVodeReInit failed: %s", st->cv_msg);
        st->cv_ready = 1;
    }
    return GB_OK;
}

static void rk4_step(gb_stepper *st, double h)
{
    const gb_model *m = st->m;
    double y[GB_NSTATE];
    double t = st->t;
#define EVAL(tt, zz, out)                                   \
    do {                                                    \
        for (int i = 0; i < GB_NSTATE; i++)                 \
            y[i] = st->ref[i] + (zz)[i];                    \
        gb_model_rhs((tt), y, (out), (void *)m);            \
    } while (0)
    EVAL(t, st->z, st->k1);
    for (int i = 0; i < GB_NSTATE; i++)
        st->tmp[i] = st->z[i] + 0.5 * h * st->k1[i];
    EVAL(t + 0.5 * h, st->tmp, st->k2);
    for (int i = 0; i < GB_NSTATE; i++)
        st->tmp[i] = st->z[i] + 0.5 * h * st->k2[i];
    EVAL(t + 0.5 * h, st->tmp, st->k3);
    for (int i = 0; i < GB_NSTATE; i++)
        st->tmp[i] = st->z[i] + h * st->k3[i];
    EVAL(t + h, st->tmp, st->k4);
#undef EVAL
    for (int i = 0; i < GB_NSTATE; i++)
        st->z[i] += h / 6.0 * (st->k1[i] + 2.0 * st->k2[i] + 2.0 * st->k3[i] + st->k4[i]);
    st->steps++;
    st->nfe += 4;
}

int gb_stepper_advance(gb_stepper *st, double t_out, double y[GB_NSTATE])
{
    if (!(t_out >= st->t))
        return gb_error_set(GB_EINVAL, "stepper: output time %g s is before the current %g s",
                            t_out, st->t);
    if (st->opt.integrator == GB_INTEGRATOR_RK4) {
        double span = t_out - st->t;
        if (span > 0.0) {
            /* Equal steps landing on t_out: the requested step when it divides the span. */
            double ns = ceil(span / st->opt.step_s * (1.0 - 1e-12));
            /* A cap on the work, which also keeps the count within a long: a step so
             * small that one output interval takes more is a setting, not physics. */
            if (!(ns <= GB_STEPPER_MAX_STEPS))
                return gb_error_set(GB_ECONFIG, "simulation.step_s = %g s would take %.3g rk4 steps "
                                    "for one output interval of %g s (at most %.0e): raise "
                                    "simulation.step_s", st->opt.step_s, ns, span,
                                    (double)GB_STEPPER_MAX_STEPS);
            long n = ns < 1.0 ? 1 : (long)ns;
            double h = span / (double)n, t0 = st->t;
            for (long i = 0; i < n; i++) {
                rk4_step(st, h);
                st->t = t0 + (double)(i + 1) * h;
            }
            st->t = t_out;
        }
        for (int i = 0; i < GB_NSTATE; i++) {
            y[i] = st->ref[i] + st->z[i];
            if (!isfinite(y[i]))
                return gb_error_set(GB_ESOLVER, "rk4 diverged at t = %g s", t_out);
        }
        return GB_OK;
    }
    if (!st->cv_ready)
        return gb_error_set(GB_EINVAL, "stepper: not reset");
    if (st->opt.integrator == GB_INTEGRATOR_RADAU5) {
        gb_radau5 *r = &st->rad;
        for (long k = 0; r->t < t_out; k++) {
            if (k >= GB_IMPLICIT_MAX_STEPS)
                return gb_error_set(GB_ECONFIG, "radau5 took more than %ld steps between two "
                                    "output times (t = %g s) with simulation.rtol = %g and "
                                    "simulation.atol = %g: loosen them", (long)GB_IMPLICIT_MAX_STEPS,
                                    r->t, st->opt.rtol, st->opt.atol);
            double limit = gb_model_next_pitch_node(st->m, r->t, st->ref[3] + r->y[3]);
            int rc = gb_radau5_step(r, limit);
            if (rc != GB_OK)
                return rc;
        }
        gb_radau5_dense(r, t_out, y);
        for (int i = 0; i < GB_NSTATE; i++)
            y[i] += st->ref[i];
        st->t = t_out;
        st->steps = r->steps;
        st->nfe = r->nfe;
        return GB_OK;
    }
    if (t_out > st->t) {
        sunrealtype tret;
        int flag = CVode(st->cv, t_out, st->nz, &tret, CV_NORMAL);
        if (flag == CV_TOO_MUCH_WORK)
            return gb_error_set(GB_ECONFIG, "cvode took more than %ld steps between two output "
                                "times (t = %g s) with simulation.rtol = %g and simulation.atol = "
                                "%g: loosen them", (long)GB_IMPLICIT_MAX_STEPS, (double)tret,
                                st->opt.rtol, st->opt.atol);
        if (flag < 0) {
            char *name = CVodeGetReturnFlagName(flag); /* malloc'd by SUNDIALS */
            int rc = gb_error_set(GB_ESOLVER, "CVODE failed at t = %g s: %s (%s)", tret,
                                  name ? name : "?", st->cv_msg);
            free(name);
            return rc;
        }
        st->t = t_out;
    }
    const double *zz = N_VGetArrayPointer(st->nz);
    for (int i = 0; i < GB_NSTATE; i++)
        y[i] = st->ref[i] + zz[i];
    long ns = 0, nf = 0;
    CVodeGetNumSteps(st->cv, &ns);
    CVodeGetNumRhsEvals(st->cv, &nf);
    st->steps = ns;
    st->nfe = nf;
    return GB_OK;
}

void gb_stepper_stats(const gb_stepper *st, long *steps, long *rhs_evals)
{
    if (steps) *steps = st->steps;
    if (rhs_evals) *rhs_evals = st->nfe;
}

/* ---- a periodic record (docs/model.md "The periodic record") ---------------------------- */

static int tape_push(gb_period_tape *tp, const gb_radau5 *r)
{
    if (tp->n == tp->cap) {
        size_t cap = tp->cap ? 2 * tp->cap : 1024;
        double *a = realloc(tp->told, cap * sizeof *a);
        if (a == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        tp->told = a;
        double *b = realloc(tp->tnew, cap * sizeof *b);
        if (b == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        tp->tnew = b;
        double (*c)[4][GB_NSTATE] = realloc(tp->cont, cap * sizeof *c);
        if (c == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        tp->cont = c;
        tp->cap = cap;
    }
    tp->told[tp->n] = r->told;
    tp->tnew[tp->n] = r->t;
    memcpy(tp->cont[tp->n], r->cont, sizeof r->cont);
    tp->n++;
    return GB_OK;
}

int gb_stepper_record_period(gb_stepper *st, double period, gb_period_tape *tape)
{
    memset(tape, 0, sizeof *tape);
    if (st->opt.integrator != GB_INTEGRATOR_RADAU5 || !st->cv_ready || !(period > 0.0))
        return gb_error_set(GB_EINVAL, "stepper: a periodic record needs a reset radau5 and a "
                            "period > 0 (got %g s)", period);
    memcpy(tape->ref, st->ref, sizeof tape->ref);
    gb_radau5 *r = &st->rad;
    const double t_end = st->t + period;
    int rc = GB_OK;
    /* the step that holds the current time, unless the integrator has not moved */
    if (r->t > r->told && (rc = tape_push(tape, r)) != GB_OK)
        goto fail;
    /* gb_stepper_advance's steps (the same limits), until t_end is inside the last */
    for (long k = 0; r->t < t_end; k++) {
        if (k >= GB_IMPLICIT_MAX_STEPS) {
            rc = gb_error_set(GB_ECONFIG, "radau5 took more than %ld steps over one period "
                              "(t = %g s) with simulation.rtol = %g and simulation.atol = %g: "
                              "loosen them", (long)GB_IMPLICIT_MAX_STEPS, r->t, st->opt.rtol,
                              st->opt.atol);
            goto fail;
        }
        double limit = gb_model_next_pitch_node(st->m, r->t, st->ref[3] + r->y[3]);
        if ((rc = gb_radau5_step(r, limit)) != GB_OK || (rc = tape_push(tape, r)) != GB_OK)
            goto fail;
    }
    st->steps = r->steps;
    st->nfe = r->nfe;
    return GB_OK;
fail:
    gb_period_tape_free(tape);
    return rc;
}

void gb_period_tape_eval(gb_period_tape *tape, double t, double y[GB_NSTATE])
{
    /* the step [told, tnew] holding t (the first whose end is not before it: as
     * gb_stepper_advance, which stops at the first step ending at or past t); from the
     * last look-up's, as the record's times mostly increase */
    size_t i = tape->hint < tape->n ? tape->hint : 0;
    if (i > 0 && tape->tnew[i - 1] >= t)
        i = 0;
    while (i + 1 < tape->n && tape->tnew[i] < t)
        i++;
    tape->hint = i;
    gb_radau5_dense_poly((const double (*)[GB_NSTATE])tape->cont[i], tape->told[i], tape->tnew[i],
                         t, y);
    for (int k = 0; k < GB_NSTATE; k++)
        y[k] += tape->ref[k];
}

void gb_period_tape_free(gb_period_tape *tape)
{
    free(tape->told);
    free(tape->tnew);
    free(tape->cont);
    memset(tape, 0, sizeof *tape);
}

double gb_stepper_weight(const gb_stepper *st, int i, const double y[GB_NSTATE])
{
    return 1.0 / (st->rad.atol[i] + st->rad.rtol * fabs(y[i] - st->ref[i]));
}
