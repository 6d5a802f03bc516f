/* The model's time integration for the numerical bench (docs/model.md): from the mean
 * operating point, the settling, then the state at every output time handed to an
 * observer. Physics only: what is recorded, and how, is the bench's (src/bench). */
#include "model/model_internal.h"

#include "gearbench/error.h"

#include <math.h>
#include <string.h>

/* the stepper's options, with rk4's step fitted to the output interval */
static void stepper_setup(const gb_params *p, double dt, gb_stepper_options *opt, double *h_rk4)
{
    gb_stepper_options_from_params(opt, p);
    *h_rk4 = 0.0;
    if (opt->integrator == GB_INTEGRATOR_RK4) {
        /* The largest step not above the request that divides the output interval. */
        double sub = ceil(dt / opt->step_s * (1.0 - 1e-12));
        *h_rk4 = dt / (sub < 1.0 ? 1.0 : sub);
        opt->step_s = *h_rk4;
    }
}

int gb_model_integrate(const gb_model *m, size_t extra, gb_model_start_fn start, gb_model_sample_fn fn,
                       void *user, gb_progress_fn progress, void *progress_user, gb_model_run *run)
{
    if (m == NULL || run == NULL)
        return gb_error_set(GB_EINVAL, "gb_model_integrate: NULL argument");
    const gb_params *p = &m->p;
    memset(run, 0, sizeof *run);
    run->model = m;
    run->fs = p->sample_rate_Hz;
    const double dt = 1.0 / run->fs;
    run->n_settle = (size_t)llround(p->settle_s * run->fs);
    run->n = (size_t)llround(p->duration_s * run->fs);
    const size_t n_settle = run->n_settle, n = run->n;

    gb_stepper_options opt;
    stepper_setup(p, dt, &opt, &run->h_rk4);
    double u0[GB_NDOF], delta0, k0;
    int rc = gb_model_statics_core(m, u0, &delta0, &k0);
    if (rc != GB_OK)
        return rc;
    gb_stepper *st = gb_stepper_create(m, &opt);
    if (st == NULL)
        return gb_error_code();
    double y[GB_NSTATE] = {0};
    memcpy(y, u0, sizeof u0);
    if ((rc = gb_stepper_reset(st, 0.0, y)) != GB_OK)
        goto done;
    if (start != NULL && (rc = start(run, user)) != GB_OK)
        goto done;

    /* Settling: integrate straight through (cvode picks its steps, rk4 uses h_rk4). */
    const double t_total = (double)(n_settle + n) * dt;
    if (n_settle > 0 && (rc = gb_stepper_advance(st, (double)n_settle * dt, y)) != GB_OK)
        goto done;
    if (progress != NULL &&
        progress(t_total > 0 ? (double)n_settle * dt / t_total : 0, progress_user)) {
        rc = gb_error_set(GB_ECANCELLED, "cancelled");
        goto done;
    }
    const size_t every = n / 200 + 1;
    gb_model_state s;
    for (size_t j = 0; j < n + extra; j++) {
        double t = (double)(n_settle + j) * dt;
        if ((rc = gb_stepper_advance(st, t, y)) != GB_OK)
            goto done;
        gb_model_evaluate(m, t, y, &s);
        if (fn != NULL && (rc = fn(run, j, &s, user)) != GB_OK)
            goto done;
        if (j < n && progress != NULL && (j % every == every - 1 || j + 1 == n) &&
            progress((double)(n_settle + j + 1) * dt / t_total, progress_user)) {
            rc = gb_error_set(GB_ECANCELLED, "cancelled");
            goto done;
        }
    }
done:
    gb_stepper_stats(st, &run->steps, &run->rhs_evals);
    gb_stepper_destroy(st);
    return rc;
}
