/* The periodic record (gb_params.periodic_record, docs/model.md "The periodic record"):
 * on the shipped gearbox with the shipped campaign's motor ripple (order 2), one worm
 * revolution integrated after the settling and repeated gives the integrated record:
 * the first period to the bit, the rest within the integrator's own error (a few atol
 * of displacement times the bearing stiffness), in a fraction of the steps; the state's
 * change over the period is at the tolerance's level (the settled state is periodic);
 * an unsettled one (a settling too short) is not repeated: the record is integrated on.
 * Where the excitation has no period of a worm revolution (a ripple in Hz or at a
 * fractional order, a speed law, the worm at rest), with another integrator than radau5,
 * or when the record is not longer than a period, the whole record is integrated: the
 * same bits as without the request. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/model.h"
/* gb_model_integrate and its run are internal to src/model */
#include "../src/model/model_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* what a run hands its observer: the bearing forces and the vibration, per sample */
typedef struct trace {
    size_t n;
    double *f;   /* [n 8] bearing forces (N, N m) */
    double *u;   /* [n 8] vibration (m, rad) */
} trace;

static int collect(const gb_model_run *run, size_t j, const gb_model_state *s, void *user)
{
    trace *tr = user;
    if (j >= run->n)
        return GB_OK;
    memcpy(tr->f + 8 * j, s->bearing, 8 * sizeof *s->bearing);
    memcpy(tr->u + 8 * j, s->u, 8 * sizeof *s->u);
    return GB_OK;
}

static void run(const gb_params *p, trace *tr, gb_model_run *out)
{
    gb_model *m = gb_model_create(p);
    assert_non_null(m);
    tr->n = (size_t)llround(p->duration_s * p->sample_rate_Hz);
    tr->f = calloc(8 * tr->n, sizeof *tr->f);
    tr->u = calloc(8 * tr->n, sizeof *tr->u);
    assert_non_null(tr->f);
    assert_non_null(tr->u);
    assert_int_equal(gb_model_integrate(m, 0, NULL, collect, tr, NULL, NULL, out), GB_OK);
    gb_model_destroy(m);
}

static void trace_free(trace *tr)
{
    free(tr->f);
    free(tr->u);
}

/* the shipped gearbox at the shipped campaign's first test (1200 rpm, 4 N m, ripple 0.01 %
 * at order 2), at the fit's tolerances */
static void shipped(gb_params *p)
{
    char path[GB_PATH_MAX];
    assert_int_equal(gb_params_default_path(path, sizeof path), GB_OK);
    gb_params_init(p);
    assert_int_equal(gb_params_load(p, path), GB_OK);
    p->integrator = GB_INTEGRATOR_RADAU5;
    p->worm_speed_rad_s = 1200.0 * 2.0 * M_PI / 60.0;
    p->gear_torque_Nm = 4.0;
    p->speed_ripple_fraction = 1e-4;
    p->speed_ripple_order = 2;
    p->rtol = 1e-11;
    p->atol = 1e-16;
    p->settle_s = 0.1;
    p->duration_s = 0.4;   /* 8 revolutions */
}

static void periodic_record_is_the_integrated_record(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    trace a, b;
    gb_model_run ra, rb;
    run(&p, &a, &ra);
    p.periodic_record = 1;
    run(&p, &b, &rb);
    const double T = 2.0 * M_PI / p.worm_speed_rad_s, dt = 1.0 / p.sample_rate_Hz;
    assert_true(ra.period_s == 0.0);
    assert_true(rb.period_s == T);
    /* the settled state repeats over the period to the integrator's tolerance */
    print_message("period %.4g s, mismatch %.3g tolerances, steps %ld against %ld\n", rb.period_s,
                  rb.period_mismatch, rb.steps, ra.steps);
    assert_true(rb.period_mismatch < 10.0);
    /* a revolution and a half of steps against eight and a half */
    assert_true(rb.steps < ra.steps / 3);
    const size_t n = a.n;
    size_t first = 0;   /* samples inside the first period: t - t_s < T */
    while (first < n && (double)(ra.n_settle + first) * dt - (double)ra.n_settle * dt < T)
        first++;
    assert_true(first >= 1279 && first <= 1281);
    assert_memory_equal(a.f, b.f, 8 * first * sizeof *a.f);
    assert_memory_equal(a.u, b.u, 8 * first * sizeof *a.u);
    /* after it, each force within 20 atol of displacement through its bearing (k_b =
     * 1e8 N/m: 2e-7 N), against a fluctuation of about 3e-4 N rms */
    for (int i = 0; i < 8; i++) {
        if (i == 3 || i == 7)
            continue;   /* the shaft and the free gear rotation */
        double mean = 0.0, rms = 0.0, worst = 0.0;
        for (size_t j = 0; j < n; j++)
            mean += a.f[8 * j + i] / (double)n;
        for (size_t j = 0; j < n; j++) {
            double d = a.f[8 * j + i] - mean;
            rms += d * d / (double)n;
            worst = fmax(worst, fabs(a.f[8 * j + i] - b.f[8 * j + i]));
        }
        print_message("force %d: rms %.3g N, largest difference %.3g N\n", i, sqrt(rms), worst);
        assert_true(sqrt(rms) > 1e-4);
        assert_true(worst <= 20.0 * p.atol * 1e8);
    }
    /* the worm's twist within 20 atol */
    for (size_t j = 0; j < n; j++)
        assert_true(fabs(a.u[8 * j + 3] - b.u[8 * j + 3]) <= 20.0 * p.atol);
    trace_free(&a);
    trace_free(&b);
}

/* p with and without the request: the same bits, and no period taken */
static void same_without_a_period(gb_params p, const char *what)
{
    trace a, b;
    gb_model_run ra, rb;
    p.periodic_record = 0;
    run(&p, &a, &ra);
    p.periodic_record = 1;
    run(&p, &b, &rb);
    if (rb.period_s != 0.0)
        fail_msg("%s: a period of %g s taken", what, rb.period_s);
    assert_memory_equal(a.f, b.f, 8 * a.n * sizeof *a.f);
    assert_memory_equal(a.u, b.u, 8 * a.n * sizeof *a.u);
    assert_true(ra.steps == rb.steps);
    trace_free(&a);
    trace_free(&b);
}

static void without_a_period_the_whole_record_is_integrated(void **state)
{
    (void)state;
    gb_params p, q;
    shipped(&p);
    p.rtol = 1e-6;   /* (the refusals are what is tested, not the accuracy) */
    p.atol = 1e-12;
    p.settle_s = 0.01;
    p.duration_s = 0.12;   /* more than two revolutions */
    q = p;
    q.speed_ripple_order = 2.5;   /* repeats every two revolutions */
    same_without_a_period(q, "ripple order 2.5");
    q = p;
    q.speed_ripple_order = 0;
    q.speed_ripple_Hz = 40;
    same_without_a_period(q, "ripple at 40 Hz");
    q = p;
    q.integrator = GB_INTEGRATOR_CVODE;
    same_without_a_period(q, "cvode");
    q = p;
    q.speed_ripple_fraction = 0;
    q.speed_ripple_order = 0;
    snprintf(q.speed_profile, sizeof q.speed_profile, "ramp:1200:1300:0.12");
    same_without_a_period(q, "a speed law");
    q = p;
    q.speed_ripple_fraction = 0;
    q.speed_ripple_order = 0;
    q.worm_speed_rad_s = 0;
    same_without_a_period(q, "the worm at rest");
    q = p;
    q.duration_s = 0.04;   /* shorter than the 0.05 s revolution */
    same_without_a_period(q, "a record within one period");
}

/* a settling too short to reach the steady state (1 ms, where the transient takes about
 * 10): the state's change over the period is thousands of tolerances, so the record is
 * integrated on, bit for bit the whole record, and the mismatch says why */
static void an_unsettled_state_is_not_repeated(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    p.rtol = 1e-6;
    p.atol = 1e-12;
    p.settle_s = 0.001;
    p.duration_s = 0.12;
    trace a, b;
    gb_model_run ra, rb;
    run(&p, &a, &ra);
    p.periodic_record = 1;
    run(&p, &b, &rb);
    print_message("unsettled: mismatch %.3g tolerances\n", rb.period_mismatch);
    assert_true(rb.period_s == 0.0);
    assert_true(rb.period_mismatch > 1e3);
    assert_memory_equal(a.f, b.f, 8 * a.n * sizeof *a.f);
    assert_memory_equal(a.u, b.u, 8 * a.n * sizeof *a.u);
    assert_true(ra.steps == rb.steps);
    trace_free(&a);
    trace_free(&b);
}

/* without a ripple the excitation is the mesh's alone (steps land on its pitch nodes):
 * the period is the worm revolution all the same */
static void period_without_a_ripple(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    p.speed_ripple_fraction = 0;
    p.speed_ripple_order = 0;
    p.duration_s = 0.15;
    p.periodic_record = 1;
    trace b;
    gb_model_run rb;
    run(&p, &b, &rb);
    assert_true(rb.period_s == 2.0 * M_PI / p.worm_speed_rad_s);
    assert_true(rb.period_mismatch < 10.0);
    p.periodic_record = 0;
    trace a;
    gb_model_run ra;
    run(&p, &a, &ra);
    for (size_t j = 0; j < a.n; j++)
        assert_true(fabs(a.f[8 * j + 1] - b.f[8 * j + 1]) <= 20.0 * p.atol * 1e8);
    trace_free(&a);
    trace_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(periodic_record_is_the_integrated_record),
        cmocka_unit_test(without_a_period_the_whole_record_is_integrated),
        cmocka_unit_test(period_without_a_ripple),
        cmocka_unit_test(an_unsettled_state_is_not_repeated),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
