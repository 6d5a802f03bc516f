/* The tachometer (docs/tach.md): IAS accuracy against the exact mean speed over each
 * pulse interval (steady speeds, noisy pulses, sinc vs linear edges), missing and extra
 * pulses refused and repaired, the not-a-knot shaft angle spline and its inverse, the
 * angle grid, angle channels, and failure paths. Tape geometry is in test_tape.c. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "synth_signals.h"

#include "gearbench/error.h"
#include "gearbench/tach.h"
/* white box: the uniform-grid inverse behind gb_tach_angle_grid */
#include "../src/dsp/tach_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double FS = 25600.0;

/* index of the truth edge nearest to t (walk from *j) */
static size_t nearest(const double *truth, size_t nt, double t, size_t *j)
{
    while (*j + 1 < nt && fabs(truth[*j + 1] - t) < fabs(truth[*j] - t))
        (*j)++;
    return *j;
}

/* rms relative IAS error against the exact mean speed over each interval; ideal tape */
static double ias_rel_rms(const gb_tach *tach, const double *truth, size_t nt, int ppr)
{
    double *tm, *rpm;
    size_t n;
    assert_int_equal(gb_tach_ias(tach, &tm, &rpm, &n), GB_OK);
    const double *te = gb_tach_edge_times(tach);
    size_t j = 0, used = 0;
    double acc = 0.0;
    for (size_t i = 0; i < n; i++) {
        size_t a = nearest(truth, nt, te[i], &j);
        size_t jb = j;
        size_t b = nearest(truth, nt, te[i + 1], &jb);
        if (b != a + 1)
            continue;
        double true_rpm = 60.0 / ppr / (truth[b] - truth[a]);
        double e = rpm[i] / true_rpm - 1.0;
        acc += e * e;
        used++;
    }
    assert_true(used + 4 >= n);
    free(tm);
    free(rpm);
    return sqrt(acc / (double)used);
}

/* the target: 0.05 % rms at steady 1200-2100 rpm, 25 ppr, 25.6 kHz, with noise
 * on the pulses (20 mV rms on 5 V: timing noise ~4e-3 sample, 0.02 % of an interval) */
static void test_ias_accuracy_steady(void **state)
{
    (void)state;
    const double speeds[] = { 1200.0, 1800.0, 2100.0 };
    for (int s = 0; s < 3; s++) {
        gb_speed_profile p = gb_profile_steady(speeds[s]);
        p.phase0 = 0.1;
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, 25);
        gb_test_train tr;
        assert_int_equal(gb_test_pulse_train(&p, 2.0, FS, &so, 0.02, 100 + s, &tr), GB_OK);
        gb_tach_options to;
        gb_tach_options_init(&to, 25);
        gb_tach *t = gb_tach_from_pulses(tr.x, tr.n, FS, &to);
        assert_non_null(t);
        double e_sinc = ias_rel_rms(t, tr.edges, tr.n_edges, 25);
        assert_close(gb_tach_mean_rpm(t), speeds[s], 0.0, 2e-5);
        assert_int_equal(gb_tach_report(t)->missing, 0);
        assert_int_equal(gb_tach_report(t)->extra, 0);
        gb_tach_destroy(t);
        to.edges.method = GB_EDGE_LINEAR;
        t = gb_tach_from_pulses(tr.x, tr.n, FS, &to);
        assert_non_null(t);
        double e_lin = ias_rel_rms(t, tr.edges, tr.n_edges, 25);
        gb_tach_destroy(t);
        print_message("IAS rms error at %.0f rpm: sinc %.4f %%, linear %.4f %%\n", speeds[s],
                      100.0 * e_sinc, 100.0 * e_lin);
        assert_true(e_sinc < 5e-4);
        /* noise alone: sqrt(2) * 4.4e-3 / (samples per pulse) */
        double noise = sqrt(2.0) * 0.02 / 4.5 / (FS * 60.0 / (speeds[s] * 25.0));
        assert_true(e_sinc < 1.5 * noise);
        /* the linear crossing's phase bias (3e-2 sample rms per edge) costs more */
        assert_true(e_lin > 2.0 * e_sinc);
        gb_test_train_free(&tr);
    }
}

/* the speed fluctuates by a few percent (slow and once per revolution): the IAS is
 * still the exact interval mean speed within the noise */
static void test_ias_fluctuating_speed(void **state)
{
    (void)state;
    gb_speed_profile p = { 1800.0, 0.03, 0.7, 0.01, 1, 0.2 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 2.0, FS, &so, 0.02, 7, &tr), GB_OK);
    gb_tach_options to;
    gb_tach_options_init(&to, 25);
    gb_tach *t = gb_tach_from_pulses(tr.x, tr.n, FS, &to);
    assert_non_null(t);
    double e = ias_rel_rms(t, tr.edges, tr.n_edges, 25);
    print_message("IAS rms error with 3 %% + 1 %% speed fluctuation: %.4f %%\n", 100.0 * e);
    assert_true(e < 5e-4);
    /* theta(t) between the pulses: the spline against the analytic angle (relative to
     * the first edge), at mid-interval times */
    const gb_shaft_angle *sa = gb_tach_shaft_angle(t);
    const double *te = gb_tach_edge_times(t);
    double th0 = gb_profile_theta(&p, te[0]), worst = 0.0;
    for (size_t k = 10; k + 10 < gb_tach_edge_count(t); k++) {
        double tt = 0.5 * (te[k] + te[k + 1]);
        worst = fmax(worst, fabs(gb_shaft_angle_at(sa, tt) - (gb_profile_theta(&p, tt) - th0)));
    }
    /* order-1 fluctuation of 0.01 rad: spline error ~ (2 pi / 25)^4 / 384 * 0.01 ~ 1e-7,
     * the timing noise 4e-3 sample ~ 3e-5 rad */
    print_message("spline angle error between pulses: max %.3g rad\n", worst);
    assert_true(worst < 1.5e-4);
    gb_tach_destroy(t);
    gb_test_train_free(&tr);
}

static double *copy_without(const double *x, size_t n, size_t drop_from, size_t drop_n)
{
    double *y = malloc(n * sizeof *y);
    size_t w = 0;
    for (size_t i = 0; i < n; i++)
        if (i < drop_from || i >= drop_from + drop_n)
            y[w++] = x[i];
    return y;
}

static void test_missing_pulse_refused_and_repaired(void **state)
{
    (void)state;
    gb_speed_profile p = { 1800.0, 0.01, 0.7, 0.0, 1, 0.1 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.0, 1, &tr), GB_OK);
    size_t n = tr.n_edges;
    double *one = copy_without(tr.edges, n, 300, 1);
    gb_tach_options to;
    gb_tach_options_init(&to, 25);
    assert_null(gb_tach_from_edges(one, n - 1, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    char expect[64];
    snprintf(expect, sizeof expect, "missing pulse at t = %.6f s", tr.edges[299]);
    assert_non_null(strstr(gb_error_message(), expect));
    /* repaired: one edge inserted halfway, close to the true one */
    to.policy = GB_PULSES_REPAIR;
    gb_tach *t = gb_tach_from_edges(one, n - 1, &to);
    assert_non_null(t);
    assert_int_equal(gb_tach_edge_count(t), n);
    assert_int_equal(gb_tach_report(t)->missing, 1);
    assert_int_equal(gb_tach_report(t)->extra, 0);
    assert_close(gb_tach_report(t)->first_bad_time, tr.edges[299], 1e-12, 0.0);
    /* a 1 % speed drift over one interval: the midpoint is off by ~1e-4 of an interval */
    assert_close(gb_tach_edge_times(t)[300], tr.edges[300], 1e-7, 0.0);
    gb_tach_destroy(t);
    /* two in a row */
    double *two = copy_without(tr.edges, n, 500, 2);
    t = gb_tach_from_edges(two, n - 2, &to);
    assert_non_null(t);
    assert_int_equal(gb_tach_report(t)->missing, 2);
    assert_int_equal(gb_tach_edge_count(t), n);
    gb_tach_destroy(t);
    free(one);
    free(two);

    /* from the sampled pulses: one pulse blanked out (a dirty stripe) */
    size_t a = (size_t)(tr.edges[200] * FS) - 5, b = (size_t)(tr.edges[201] * FS) - 5;
    for (size_t i = a; i < b; i++)
        tr.x[i] = 0.0;
    gb_tach_options_init(&to, 25);
    assert_null(gb_tach_from_pulses(tr.x, tr.n, FS, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "missing pulse"));
    to.policy = GB_PULSES_REPAIR;
    t = gb_tach_from_pulses(tr.x, tr.n, FS, &to);
    assert_non_null(t);
    assert_int_equal(gb_tach_report(t)->missing, 1);
    gb_tach_destroy(t);
    gb_test_train_free(&tr);
}

static void test_extra_pulse_refused_and_repaired(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(1500.0);
    p.phase0 = 0.1;
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.0, 1, &tr), GB_OK);
    size_t n = tr.n_edges;
    double *x = malloc((n + 1) * sizeof *x);
    /* a glitch 30 % into interval 400 */
    memcpy(x, tr.edges, 401 * sizeof *x);
    x[401] = tr.edges[400] + 0.3 * (tr.edges[401] - tr.edges[400]);
    memcpy(x + 402, tr.edges + 401, (n - 401) * sizeof *x);
    gb_tach_options to;
    gb_tach_options_init(&to, 25);
    assert_null(gb_tach_from_edges(x, n + 1, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "extra pulse"));
    to.policy = GB_PULSES_REPAIR;
    gb_tach *t = gb_tach_from_edges(x, n + 1, &to);
    assert_non_null(t);
    assert_int_equal(gb_tach_report(t)->extra, 1);
    assert_int_equal(gb_tach_report(t)->missing, 0);
    assert_int_equal(gb_tach_edge_count(t), n);
    /* the tach's own copy of the repair list: the glitch, at its time */
    assert_int_equal(gb_tach_report(t)->n_repairs, 1);
    assert_true(gb_tach_report(t)->repairs[0].time_s == x[401]);
    assert_int_equal(gb_tach_report(t)->repairs[0].kind, GB_PULSE_REMOVED);
    for (size_t i = 0; i < n; i++)
        assert_true(gb_tach_edge_times(t)[i] == tr.edges[i]);
    gb_tach_destroy(t);
    /* a glitch before the first edge and after the last */
    double *y = malloc((n + 2) * sizeof *y);
    y[0] = tr.edges[0] - 0.2 * (tr.edges[1] - tr.edges[0]);
    memcpy(y + 1, tr.edges, n * sizeof *y);
    y[n + 1] = tr.edges[n - 1] + 0.1 * (tr.edges[1] - tr.edges[0]);
    t = gb_tach_from_edges(y, n + 2, &to);
    assert_non_null(t);
    assert_int_equal(gb_tach_report(t)->extra, 2);
    assert_true(gb_tach_edge_times(t)[0] == tr.edges[0]);
    assert_true(gb_tach_edge_times(t)[n - 1] == tr.edges[n - 1]);
    gb_tach_destroy(t);
    /* an edge moved by half an interval is neither: refused by both policies */
    memcpy(x, tr.edges, n * sizeof *x);
    x[600] = 0.5 * (tr.edges[600] + tr.edges[601]);
    assert_null(gb_tach_from_edges(x, n, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "irregular pulse interval"));
    free(x);
    free(y);
    gb_test_train_free(&tr);
}

static void test_pulses_check_direct(void **state)
{
    (void)state;
    double *t = malloc(100 * sizeof *t);
    size_t n = 100;
    for (size_t i = 0; i < n; i++)
        t[i] = 0.01 * (double)i;
    gb_pulse_report r;
    assert_int_equal(gb_pulses_check(&t, &n, GB_PULSES_REFUSE, 0.35, &r), GB_OK);
    assert_int_equal(r.missing, 0);
    assert_true(isnan(r.first_bad_time));
    /* a 4x interval: 3 missing */
    memmove(t + 50, t + 53, 47 * sizeof *t);
    n = 97;
    assert_int_equal(gb_pulses_check(&t, &n, GB_PULSES_REFUSE, 0.35, &r), GB_EDATA);
    assert_int_equal(r.missing, 3);
    assert_int_equal(n, 97);
    assert_int_equal(gb_pulses_check(&t, &n, GB_PULSES_REPAIR, 0.35, &r), GB_OK);
    assert_int_equal(n, 100);
    for (size_t i = 0; i < n; i++)
        assert_close(t[i], 0.01 * (double)i, 1e-12, 0.0);
    /* the three inserted edges, listed */
    assert_int_equal(r.n_repairs, 3);
    for (size_t k = 0; k < 3; k++) {
        assert_int_equal(r.repairs[k].kind, GB_PULSE_INSERTED);
        assert_close(r.repairs[k].time_s, 0.01 * (double)(50 + k), 1e-12, 0.0);
    }
    gb_pulse_report_clear(&r);
    assert_int_equal(gb_pulses_check(&t, &n, GB_PULSES_REPAIR, 0.0, &r), GB_EINVAL);
    assert_int_equal(gb_pulses_check(&t, &n, GB_PULSES_REPAIR, 0.5, &r), GB_EINVAL);
    t[10] = t[9];
    assert_int_equal(gb_pulses_check(&t, &n, GB_PULSES_REPAIR, 0.35, &r), GB_EDATA);
    free(t);
}

static void test_tach_failures(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(1800.0);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 0.5, FS, &so, 0.0, 1, &tr), GB_OK);
    gb_tach_options to;
    gb_tach_options_init(&to, 0);
    assert_null(gb_tach_from_pulses(tr.x, tr.n, FS, &to));   /* ppr 0 */
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_tach_from_edges(tr.edges, tr.n_edges, &to));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_tach_options_init(&to, 25);
    to.tolerance = 0.6;
    assert_null(gb_tach_from_pulses(tr.x, tr.n, FS, &to));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_tach_options_init(&to, 25);
    double cal[25] = { 0 };
    to.tape_angles = cal;
    to.tape_correction = 1;
    assert_null(gb_tach_from_pulses(tr.x, tr.n, FS, &to));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_tach_options_init(&to, 25);
    /* too few pulses for one revolution: 0.03 s at 1800 rpm is 22 edges of 25 */
    assert_null(gb_tach_from_pulses(tr.x, (size_t)(0.03 * FS), FS, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "whole revolution"));
    /* non-monotone edge list */
    double *e = malloc(tr.n_edges * sizeof *e);
    memcpy(e, tr.edges, tr.n_edges * sizeof *e);
    e[100] = e[99] - 1e-6;
    assert_null(gb_tach_from_edges(e, tr.n_edges, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "not increasing"));
    e[100] = NAN;
    assert_null(gb_tach_from_edges(e, tr.n_edges, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    free(e);
    /* NaN in the pulse channel; a constant channel */
    tr.x[1234] = NAN;
    assert_null(gb_tach_from_pulses(tr.x, tr.n, FS, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "1234"));
    for (size_t i = 0; i < tr.n; i++)
        tr.x[i] = 0.7;
    assert_null(gb_tach_from_pulses(tr.x, tr.n, FS, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "constant"));
    gb_tach_destroy(NULL);
    gb_test_train_free(&tr);
}

/* ---- the shaft angle spline ----------------------------------------------------------- */

static double cubic(double t) { return 0.3 + 2.0 * t + 0.1 * t * t - 0.01 * t * t * t; }
static double dcubic(double t) { return 2.0 + 0.2 * t - 0.03 * t * t; }

static void test_shaft_angle_spline(void **state)
{
    (void)state;
    /* not-a-knot reproduces a cubic exactly, on irregular knots */
    double t[12], y[12];
    gb_test_rng r;
    gb_test_rng_seed(&r, 3);
    double tt = 0.0;
    for (int i = 0; i < 12; i++) {
        t[i] = tt;
        y[i] = cubic(tt);
        tt += 0.5 + gb_test_rng_uniform(&r);
    }
    gb_shaft_angle *sa = gb_shaft_angle_create(t, y, 12);
    assert_non_null(sa);
    for (double x = t[0]; x <= t[11]; x += 0.0371) {
        assert_close(gb_shaft_angle_at(sa, x), cubic(x), 1e-12, 0.0);
        assert_close(gb_shaft_angle_speed(sa, x), dcubic(x), 1e-11, 0.0);
    }
    /* clamped outside the knot range */
    assert_close(gb_shaft_angle_at(sa, -5.0), y[0], 0.0, 0.0);
    assert_close(gb_shaft_angle_at(sa, 1e9), y[11], 0.0, 0.0);
    double t0, t1, y0, y1;
    gb_shaft_angle_range(sa, &t0, &t1, &y0, &y1);
    assert_true(t0 == t[0] && t1 == t[11] && y0 == y[0] && y1 == y[11]);
    /* the inverse, ascending angles */
    double th[200], ti[200];
    for (int i = 0; i < 200; i++)
        th[i] = y[0] + (y[11] - y[0]) * i / 199.0;
    assert_int_equal(gb_shaft_angle_times(sa, th, 200, ti), GB_OK);
    for (int i = 0; i < 200; i++)
        assert_close(cubic(ti[i]), th[i], 1e-12, 0.0);
    /* not ascending, out of range */
    th[5] = th[4] - 0.1;
    assert_int_equal(gb_shaft_angle_times(sa, th, 200, ti), GB_EINVAL);
    th[5] = y[11] + 1.0;
    assert_int_equal(gb_shaft_angle_times(sa, th + 5, 1, ti), GB_EINVAL);
    gb_shaft_angle_destroy(sa);
    gb_shaft_angle_destroy(NULL);

    /* smooth non-polynomial: error within the fourth-order bound 5/384 h^4 max|f''''| */
    enum { M = 101 };
    double tk[M], yk[M];
    const double w = 2.0 * M_PI, A = 0.05, h = 1.0 / 25.0;   /* 25 knots per period */
    for (int i = 0; i < M; i++) {
        tk[i] = i * h;
        yk[i] = w * tk[i] + A * sin(w * tk[i]);
    }
    sa = gb_shaft_angle_create(tk, yk, M);
    assert_non_null(sa);
    double worst = 0.0;
    for (double x = 0.5; x < 3.5; x += 0.001)
        worst = fmax(worst, fabs(gb_shaft_angle_at(sa, x) - (w * x + A * sin(w * x))));
    double bound = 5.0 / 384.0 * pow(h, 4) * A * pow(w, 4);
    print_message("spline interior error %.3g rad, bound %.3g\n", worst, bound);
    assert_true(worst <= bound);
    gb_shaft_angle_destroy(sa);

    /* a spline that overshoots backwards is refused */
    double tb[6] = { 0, 1, 2, 3, 4, 5 }, yb[6] = { 0, 1, 1.0001, 1.0002, 6, 7 };
    assert_null(gb_shaft_angle_create(tb, yb, 6));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "not monotone"));
    assert_null(gb_shaft_angle_create(tb, yb, 3));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    yb[3] = yb[2];
    assert_null(gb_shaft_angle_create(tb, yb, 6));
    assert_int_equal(gb_error_code(), GB_EINVAL);
}

/* The uniform-grid inverse (its vectorised fast path on gently varying pieces: in shape
 * 0 the fifth-order series alone where its error bound is below a quarter ulp of t, on
 * every piece after 0.26 s, one Newton step after the third-order one on the others;
 * the careful walk on strongly accelerating ones) equals the general inverse to rounding, and maps back
 * onto the grid angles: theta(t_j) = theta0 + 2 pi j / S. */
static void test_uniform_inverse(void **state)
{
    (void)state;
    enum { NK = 400, S = 128 };
    double t[NK], y[NK];
    for (int shape = 0; shape < 2; shape++) {
        for (int i = 0; i < NK; i++) {
            t[i] = 2e-3 * i;
            /* 0: 20 rev/s with a 2 % fluctuation (fast path); 1: speeding up from 2 to
             * 80 rev/s over the record (|c2 / s| h up to 0.1: the careful walk) */
            y[i] = shape == 0 ? 2.0 * M_PI * 20.0 * (t[i] + 0.02 / (2.0 * M_PI * 1.3) * sin(2.0 * M_PI * 1.3 * t[i]))
                              : 2.0 * M_PI * (2.0 * t[i] + 48.75 * t[i] * t[i]);
        }
        gb_shaft_angle *sa = gb_shaft_angle_create(t, y, NK);
        assert_non_null(sa);
        const double theta0 = y[3] + 0.01;
        const size_t m = (size_t)((y[NK - 4] - theta0) / (2.0 * M_PI) * S);
        double *tu = malloc(m * sizeof *tu), *tg = malloc(m * sizeof *tg), *th = malloc(m * sizeof *th);
        assert_non_null(tu);
        assert_non_null(tg);
        assert_non_null(th);
        for (size_t j = 0; j < m; j++)
            th[j] = theta0 + 2.0 * M_PI * (double)j / (double)S;
        assert_int_equal(gb_shaft_angle_times_uniform(sa, theta0, S, m, tu), GB_OK);
        assert_int_equal(gb_shaft_angle_times(sa, th, m, tg), GB_OK);
        for (size_t j = 0; j < m; j++) {
            /* rounding level: a few ulps of the record's times and angles */
            assert_close(tu[j], tg[j], 4e-16 * t[NK - 1], 0.0);
            assert_close(gb_shaft_angle_at(sa, tu[j]), th[j], 4e-16 * y[NK - 1], 0.0);
        }
        free(tu);
        free(tg);
        free(th);
        gb_shaft_angle_destroy(sa);
    }
}

static void test_angle_grid(void **state)
{
    (void)state;
    gb_speed_profile p = { 1800.0, 0.03, 0.7, 0.0, 1, 0.4 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.0, 1, &tr), GB_OK);
    gb_tach_options to;
    gb_tach_options_init(&to, 25);
    gb_tach *t = gb_tach_from_pulses(tr.x, tr.n, FS, &to);
    assert_non_null(t);
    assert_int_equal(gb_tach_first_stripe(t), 0);
    assert_null(gb_tach_stripe_angles(t));
    const size_t S = 64;
    const double margin = 0.05;
    double th0, *tq;
    size_t R;
    assert_int_equal(gb_tach_angle_grid(t, S, margin, &th0, &R, &tq), GB_OK);
    const double *te = gb_tach_edge_times(t);
    /* starts on the first edge of stripe 0 at or after the margin */
    size_t k = 0;
    while (te[k] < margin)
        k += 25;
    assert_close(tq[0], te[k], 1e-12, 0.0);
    assert_close(th0, 2.0 * M_PI * (double)(k / 25), 1e-9, 0.0);
    /* whole revolutions that end before last edge - margin */
    assert_true(tq[R * S - 1] < te[gb_tach_edge_count(t) - 1] - margin);
    double th_end = gb_shaft_angle_at(gb_tach_shaft_angle(t), te[gb_tach_edge_count(t) - 1] - margin);
    assert_true(th0 + 2.0 * M_PI * (double)(R + 1) > th_end);
    /* grid angles: the true shaft angle advances by 2 pi / S between grid times, to the
     * spline's accuracy */
    double base = gb_profile_theta(&p, tq[0]);
    for (size_t j = 0; j < R * S; j += 7)
        assert_close(gb_profile_theta(&p, tq[j]) - base, 2.0 * M_PI * (double)j / S, 2e-6, 0.0);
    free(tq);
    assert_int_equal(gb_tach_angle_grid(t, 1, margin, &th0, &R, &tq), GB_EINVAL);
    assert_int_equal(gb_tach_angle_grid(t, S, -1.0, &th0, &R, &tq), GB_EINVAL);
    assert_int_equal(gb_tach_angle_grid(t, S, 0.49, &th0, &R, &tq), GB_EDATA);
    assert_null(tq);
    gb_tach_destroy(t);
    gb_test_train_free(&tr);
}

static void test_tach_from_angle(void **state)
{
    (void)state;
    gb_speed_profile p = { 1200.0, 0.03, 0.7, 0.01, 1, 1.0 };
    size_t n = (size_t)(1.0 * FS);
    double *th = gb_profile_sample(&p, n, FS);
    gb_tach_options to;
    gb_tach_options_init(&to, 64);
    gb_tach *t = gb_tach_from_angle(th, n, FS, 0.0, &to);
    assert_non_null(t);
    /* knots where the absolute angle crosses 2 pi k / 64: the first one after 1.0 rad is
     * k = 11, so stripe 11 */
    assert_int_equal(gb_tach_first_stripe(t), 11);
    const double *te = gb_tach_edge_times(t);
    for (size_t k = 0; k < gb_tach_edge_count(t); k += 13)
        assert_close(gb_profile_theta(&p, te[k]), 2.0 * M_PI * (11.0 + (double)k) / 64.0, 1e-10, 0.0);
    double th0, *tq;
    size_t R;
    assert_int_equal(gb_tach_angle_grid(t, 32, 0.0, &th0, &R, &tq), GB_OK);
    /* the grid starts at an absolute angle 0 mod 2 pi */
    double a = gb_profile_theta(&p, tq[0]) / (2.0 * M_PI);
    assert_close(a, floor(a + 0.5), 1e-9, 0.0);
    free(tq);
    double mean = gb_tach_mean_rpm(t);
    gb_tach_destroy(t);
    /* a shaft turning the negative way: the same speeds */
    for (size_t i = 0; i < n; i++)
        th[i] = -th[i];
    t = gb_tach_from_angle(th, n, FS, 0.0, &to);
    assert_non_null(t);
    assert_close(gb_tach_mean_rpm(t), mean, 1e-3, 0.0);
    gb_tach_destroy(t);
    /* encoder counts, 4096 per revolution, quantised */
    double *cnt = malloc(n * sizeof *cnt);
    for (size_t i = 0; i < n; i++)
        cnt[i] = floor(-th[i] / (2.0 * M_PI) * 4096.0);
    gb_tach_options_init(&to, 16);
    t = gb_tach_from_angle(cnt, n, FS, 4096.0, &to);
    assert_non_null(t);
    double *tm, *rpm;
    size_t m;
    assert_int_equal(gb_tach_ias(t, &tm, &rpm, &m), GB_OK);
    double worst = 0.0;
    for (size_t i = 0; i < m; i++)
        worst = fmax(worst, fabs(rpm[i] / (gb_profile_speed(&p, tm[i]) * 60.0 / (2.0 * M_PI)) - 1.0));
    /* one count (1/4096 rev) over a 1/16 rev interval: < 0.4 % */
    assert_true(worst < 4e-3);
    free(tm);
    free(rpm);
    gb_tach_destroy(t);
    /* goes back; NaN; too short */
    cnt[500] = cnt[499] - 3.0;
    assert_null(gb_tach_from_angle(cnt, n, FS, 4096.0, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    cnt[500] = NAN;
    assert_null(gb_tach_from_angle(cnt, n, FS, 4096.0, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_null(gb_tach_from_angle(th, 100, FS, 0.0, &to));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_null(gb_tach_from_angle(th, n, FS, -1.0, &to));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    free(cnt);
    free(th);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ias_accuracy_steady),
        cmocka_unit_test(test_ias_fluctuating_speed),
        cmocka_unit_test(test_missing_pulse_refused_and_repaired),
        cmocka_unit_test(test_extra_pulse_refused_and_repaired),
        cmocka_unit_test(test_pulses_check_direct),
        cmocka_unit_test(test_tach_failures),
        cmocka_unit_test(test_shaft_angle_spline),
        cmocka_unit_test(test_uniform_inverse),
        cmocka_unit_test(test_angle_grid),
        cmocka_unit_test(test_tach_from_angle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
