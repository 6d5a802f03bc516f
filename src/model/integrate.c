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

/* A periodic record is used when the state's change over the period is at most this many
 * of the integrator's tolerances (gb_model_run.period_mismatch). */
#define GB_PERIOD_MISMATCH_MAX 10.0

/* The period of the excitation when the run may be a periodic record (gb_params
 * periodic_record, docs/model.md "The periodic record"), else 0: radau5, a constant
 * operating point (no law), a worm turning, and a ripple, if any, locked to a whole order
 * of the worm revolution. Then k_m(p) repeats every 1 / worm_starts of a revolution and
 * the ripple every 1 / order: both every revolution, T = 2 pi / speed. */
static double record_period(const gb_model *m, const gb_stepper_options *opt)
{
    const gb_params *p = &m->p;
    if (!p->periodic_record || opt->integrator != GB_INTEGRATOR_RADAU5 || m->speed_law != NULL ||
        m->torque_law != NULL || !(p->worm_speed_rad_s > 0.0))
        return 0.0;
    if (p->speed_ripple_fraction > 0.0) {
        double o = p->speed_ripple_order;
        if (!(p->speed_ripple_Hz == 0.0 && o > 0.0 && o == floor(o)))
            return 0.0;
    }
    return 2.0 * M_PI / p->worm_speed_rad_s;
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
    gb_period_tape tape = {0};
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
    /* A periodic record: one period from the settling's end t_s integrated, the rest of
     * the record read from it at t_s + ((t - t_s) mod T), when the record is longer. */
    const double t_s = (double)n_settle * dt, T = record_period(m, &opt);
    int periodic = T > 0.0 && (double)(n + extra) * dt > T, whole_after = 0;
    if (periodic) {
        if ((rc = gb_stepper_record_period(st, T, &tape)) != GB_OK)
            goto done;
        /* the state's change over the period, in the integrator's weights */
        double y0[GB_NSTATE], y1[GB_NSTATE], worst = 0.0;
        gb_period_tape_eval(&tape, t_s, y0);
        gb_period_tape_eval(&tape, t_s + T, y1);
        for (int i = 0; i < GB_NSTATE; i++)
            worst = fmax(worst, fabs(y1[i] - y0[i]) * gb_stepper_weight(st, i, y0));
        run->period_mismatch = worst;
        tape.hint = 0;
        /* not settled (a transient left: thousands of tolerances where a settled state
         * gives 0.1 to 3, docs/model.md): the rest of the record is integrated on from the
         * period's end, which is the whole-record integration bit for bit */
        whole_after = worst > GB_PERIOD_MISMATCH_MAX;
        if (!whole_after)
            run->period_s = T;
    }
    gb_model_state s;
    for (size_t j = 0; j < n + extra; j++) {
        double t = (double)(n_settle + j) * dt;
        if (periodic && t - t_s < T) {
            /* within the first period the time itself (the same bits as advancing to it) */
            gb_period_tape_eval(&tape, t, y);
        } else if (periodic && !whole_after) {
            gb_period_tape_eval(&tape, t_s + fmod(t - t_s, T), y);
        } else if ((rc = gb_stepper_advance(st, t, y)) != GB_OK) {
            goto done;
        }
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
    gb_period_tape_free(&tape);
    gb_stepper_stats(st, &run->steps, &run->rhs_evals);
    gb_stepper_destroy(st);
    return rc;
}
