/* Pulse edges and band-limited pulse synthesis (docs/tach.md, docs/model.md numerical bench): the
 * synthesiser against an independent slow convolution, the sinc edge estimator against
 * the exact edge times (no sub-sample-phase bias that repeats with the revolution, where
 * a linear crossing has one), noise, polarity, hysteresis, levels, and failure paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "synth_signals.h"

#include "gearbench/error.h"
#include "gearbench/tach.h"
#include "../src/common/threads.h"
#include "../src/dsp/tach_internal.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_sf_bessel.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double FS = 25600.0;

/* ---- an independent reference: the ideal square wave of the analytic angle convolved
 * with the documented filter, by adaptive quadrature between exact edges ---- */
typedef struct ref_filter { double fc, norm; } ref_filter;

static double ref_h(double tau, void *par)
{
    const ref_filter *f = par;
    double T = GB_PULSE_SYNTH_HALF_LENGTH, r = tau / T;
    if (fabs(r) >= 1.0)
        return 0.0;
    double x = 2.0 * f->fc * tau;
    double sinc = x == 0.0 ? 1.0 : sin(M_PI * x) / (M_PI * x);
    double beta = GB_PULSE_SYNTH_KAISER_BETA;
    return 2.0 * f->fc * sinc * gsl_sf_bessel_I0(beta * sqrt(1.0 - r * r)) / gsl_sf_bessel_I0(beta);
}

static double ref_integral(ref_filter *f, double a, double b, gsl_integration_workspace *ws)
{
    gsl_function F = { ref_h, f };
    double r, err;
    gsl_integration_qag(&F, a, b, 1e-14, 1e-12, 1000, GSL_INTEG_GAUSS61, ws, &r, &err);
    return r;
}

/* is the ideal wave high at shaft angle th (ideal tape, duty d, stripe 0 at angle 0)? */
static int ref_high(double th, int ppr, double duty)
{
    double pos = th / (2.0 * M_PI) * ppr;
    return pos - floor(pos) < duty;
}

/* out(t_n) for sample n: integrate h over the sub-intervals of tau (samples) on which the
 * wave at t_n - tau is high; edges located by bisection on the analytic theta */
static double ref_sample(const gb_speed_profile *p, int ppr, double duty, double low, double high,
                         ref_filter *f, double n, gsl_integration_workspace *ws)
{
    const double T = GB_PULSE_SYNTH_HALF_LENGTH;
    double t_a = (n - T) / FS, t_b = (n + T) / FS;
    double th_a = gb_profile_theta(p, t_a), th_b = gb_profile_theta(p, t_b);
    /* edge angles in (th_a, th_b) */
    double step = 2.0 * M_PI / ppr;
    double cuts[64];
    int nc = 0;
    for (double k = floor(th_a / step); k * step <= th_b; k += 1.0) {
        double e1 = k * step, e2 = (k + duty) * step;
        if (e1 > th_a && e1 < th_b)
            cuts[nc++] = gb_profile_time_at(p, e1, t_a, t_b);
        if (e2 > th_a && e2 < th_b)
            cuts[nc++] = gb_profile_time_at(p, e2, t_a, t_b);
    }
    /* tau = n - t fs: walk t from t_a to t_b through the cuts */
    double acc = 0.0, t_prev = t_a;
    for (int c = 0; c <= nc; c++) {
        double t_next = c < nc ? cuts[c] : t_b;
        double mid = 0.5 * (t_prev + t_next);
        if (ref_high(gb_profile_theta(p, mid), ppr, duty))
            acc += ref_integral(f, n - t_next * FS, n - t_prev * FS, ws);
        t_prev = t_next;
    }
    return low + (high - low) * acc / f->norm;
}

static void test_synth_matches_slow_reference(void **state)
{
    (void)state;
    gb_speed_profile p = { 1800.0, 0.03, 0.7, 0.01, 1, 0.3 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 0.05, FS, &so, 0.0, 1, &tr), GB_OK);
    gsl_integration_workspace *ws = gsl_integration_workspace_alloc(1000);
    ref_filter f = { 0.45, 1.0 };
    f.norm = ref_integral(&f, -GB_PULSE_SYNTH_HALF_LENGTH, GB_PULSE_SYNTH_HALF_LENGTH, ws);
    /* samples on edges, beside them and between them (the first 32 samples see edges
     * before t = 0, where the synthesis extends theta linearly and the reference uses
     * the profile itself) */
    double maxerr = 0.0;
    size_t checked = 0;
    size_t picks[] = { 40, 200, 333, 777, 1000 };
    for (size_t i = 0; i < sizeof picks / sizeof picks[0]; i++) {
        double e = fabs(ref_sample(&p, 25, 0.5, 0.0, 5.0, &f, (double)picks[i], ws) - tr.x[picks[i]]);
        maxerr = fmax(maxerr, e);
        checked++;
    }
    for (size_t k = 3; k < tr.n_edges && k < 12; k++) {
        size_t c = (size_t)floor(tr.edges[k] * FS);
        for (size_t d = c - 1; d <= c + 2; d++) {
            double e = fabs(ref_sample(&p, 25, 0.5, 0.0, 5.0, &f, (double)d, ws) - tr.x[d]);
            maxerr = fmax(maxerr, e);
            checked++;
        }
    }
    print_message("synthesis vs slow reference: max |diff| %.3g V over %zu samples\n", maxerr, checked);
    /* table + Hermite error ~1e-13 of the span, quadrature 1e-13 */
    assert_true(maxerr < 1e-9);
    gsl_integration_workspace_free(ws);
    gb_test_train_free(&tr);
}

static void test_synth_edge_times_exact(void **state)
{
    (void)state;
    gb_speed_profile p = { 1500.0, 0.03, 0.7, 0.01, 1, 0.0 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    so.phase = 0.2;
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 0.5, FS, &so, 0.0, 1, &tr), GB_OK);
    assert_true(tr.n_edges > 300);
    double maxerr = 0.0;
    for (size_t k = 0; k < tr.n_edges; k++) {
        double th = gb_profile_theta(&p, tr.edges[k]);
        /* the edge angle is phase + 2 pi j / 25 exactly */
        double j = (th - so.phase) / (2.0 * M_PI / 25.0);
        maxerr = fmax(maxerr, fabs(j - floor(j + 0.5)) * 2.0 * M_PI / 25.0);
        if (k > 0)
            assert_true(tr.edges[k] > tr.edges[k - 1]);
    }
    /* Hermite theta at 25.6 kHz: angle error ~ h^4 theta'''' / 384 ~ 1e-13 rad */
    assert_true(maxerr < 1e-10);
    /* edges within the output span only */
    assert_true(tr.edges[0] >= 0.0 && tr.edges[tr.n_edges - 1] <= (double)(tr.n - 1) / FS);
    gb_test_train_free(&tr);
}

static void test_synth_stripes_duty_levels(void **state)
{
    (void)state;
    int ppr = 10;
    double ang[10];
    gb_test_tape(ppr, 3, -0.05, 0.01, 7, ang);
    gb_speed_profile p = gb_profile_steady(600.0);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, ppr);
    so.stripe_angles = ang;
    so.phase = 1.0;
    so.duty = 0.3;
    so.low = -1.0;
    so.high = 2.0;
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.0, 1, &tr), GB_OK);
    assert_true(tr.n_edges >= 99);
    /* every rising edge sits on phase + stripe angle (mod 2 pi) */
    for (size_t k = 0; k < tr.n_edges; k++) {
        double x = gb_profile_theta(&p, tr.edges[k]) - so.phase;
        double th = x - 2.0 * M_PI * floor(x / (2.0 * M_PI));
        double best = INFINITY;
        for (int j = 0; j < ppr; j++)
            best = fmin(best, fmin(fabs(th - ang[j]), fabs(th - ang[j] - 2.0 * M_PI)));
        assert_true(best < 1e-9);
    }
    /* levels far from edges, and the duty: the mean is low + duty * span (stripes of
     * unequal width keep the duty of each) */
    double mn = INFINITY, mx = -INFINITY, sum = 0.0;
    for (size_t i = 0; i < tr.n; i++) {
        mn = fmin(mn, tr.x[i]);
        mx = fmax(mx, tr.x[i]);
        sum += tr.x[i];
    }
    assert_close(sum / tr.n, -1.0 + 0.3 * 3.0, 5e-3, 0.0);
    assert_true(mn < -1.0 + 0.01 && mn > -1.4);   /* Gibbs overshoot ~9 % of the span */
    assert_true(mx > 2.0 - 0.01 && mx < 2.4);
    gb_test_train_free(&tr);
}

static void test_synth_negative_rotation_mirrors(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(1200.0);
    size_t n = 4000;
    double *th = gb_profile_sample(&p, n, FS), *neg = malloc(n * sizeof *neg);
    for (size_t i = 0; i < n; i++)
        neg[i] = -th[i];
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train a, b;
    assert_int_equal(gb_test_pulse_train_theta(th, n, FS, &so, 0.0, 1, &a), GB_OK);
    assert_int_equal(gb_test_pulse_train_theta(neg, n, FS, &so, 0.0, 1, &b), GB_OK);
    assert_int_equal(a.n_edges, b.n_edges);
    for (size_t i = 0; i < n; i++)
        assert_close(a.x[i], b.x[i], 1e-12, 0.0);
    gb_test_train_free(&a);
    gb_test_train_free(&b);
    free(th);
    free(neg);
}

static void test_synth_failures(void **state)
{
    (void)state;
    double th[100], out[100];
    for (int i = 0; i < 100; i++)
        th[i] = 0.1 * i;
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 0);
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    gb_pulse_synth_options_init(&so, 4);
    so.duty = 1.0;
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    gb_pulse_synth_options_init(&so, 4);
    so.high = so.low;
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    gb_pulse_synth_options_init(&so, 4);
    so.bandwidth = 1.5;
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    gb_pulse_synth_options_init(&so, 4);
    double bad[4] = { 0.0, 1.0, 0.5, 2.0 };
    so.stripe_angles = bad;
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    gb_pulse_synth_options_init(&so, 4);
    /* output longer than the angle record */
    assert_int_equal(gb_pulse_synthesize(th, 50, FS, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    assert_int_equal(gb_pulse_synthesize(th, 100, 0.0, out, 100, FS, &so, NULL, NULL), GB_EINVAL);
    assert_int_equal(gb_pulse_synthesize(th, 1, FS, out, 1, FS, &so, NULL, NULL), GB_EINVAL);
    /* the shaft goes back: a tape cannot say that */
    th[60] = th[58];
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "decreases"));
    th[60] = NAN;
    assert_int_equal(gb_pulse_synthesize(th, 100, FS, out, 100, FS, &so, NULL, NULL), GB_EDATA);
}

/* ---- the edge estimator ---------------------------------------------------------------- */

/* errors (samples) of detected edges against the truth, matched by nearest */
static size_t match_errors(const double *det, size_t nd, const double *truth, size_t nt,
                           double fs, double *err, size_t *stripe, int ppr)
{
    size_t j = 0, m = 0;
    for (size_t i = 0; i < nd; i++) {
        while (j + 1 < nt && fabs(truth[j + 1] - det[i]) < fabs(truth[j] - det[i]))
            j++;
        if (fabs(truth[j] - det[i]) * fs < 2.0) {
            err[m] = (det[i] - truth[j]) * fs;
            if (stripe != NULL)
                stripe[m] = j % (size_t)ppr;
            m++;
        }
    }
    return m;
}

/* the part of the error that repeats with the revolution: per-stripe mean over
 * revolutions (after removing the overall mean), its rms over the stripes */
static double synchronous_rms(const double *err, const size_t *stripe, size_t m, int ppr, double mean)
{
    double s[64] = { 0 };
    size_t c[64] = { 0 };
    for (size_t i = 0; i < m; i++) {
        s[stripe[i]] += err[i] - mean;
        c[stripe[i]]++;
    }
    double acc = 0.0;
    for (int j = 0; j < ppr; j++)
        acc += (s[j] / c[j]) * (s[j] / c[j]);
    return sqrt(acc / ppr);
}

typedef struct precision { double rms, mean, sync; size_t matched; } precision;

static precision edge_precision(const gb_test_train *tr, gb_edge_method method, int half, int ppr)
{
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.method = method;
    eo.sinc_half_width = half;
    double *t = NULL;
    size_t n = 0;
    assert_int_equal(gb_edges_detect(tr->x, tr->n, tr->fs, &eo, &t, &n), GB_OK);
    double *err = malloc(n * sizeof *err);
    size_t *stripe = malloc(n * sizeof *stripe);
    precision pr;
    pr.matched = match_errors(t, n, tr->edges, tr->n_edges, tr->fs, err, stripe, ppr);
    pr.rms = gb_test_rms_about_mean(err, pr.matched, &pr.mean);
    pr.sync = synchronous_rms(err, stripe, pr.matched, ppr, pr.mean);
    free(err);
    free(stripe);
    free(t);
    return pr;
}

/* docs/tach.md's case: 25 ppr at 1800 rpm, 25.6 kHz (34 2/15 samples per pulse, so the
 * sub-sample phase pattern repeats every 3 revolutions and survives any average) */
static void test_edges_sinc_precision_no_phase_bias(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(1800.0);
    p.phase0 = 0.123;
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 3.0, FS, &so, 0.0, 1, &tr), GB_OK);
    precision s32 = edge_precision(&tr, GB_EDGE_SINC, 32, 25);
    precision s16 = edge_precision(&tr, GB_EDGE_SINC, 16, 25);
    precision lin = edge_precision(&tr, GB_EDGE_LINEAR, 32, 25);
    print_message("edge error (samples) rms / rev-synchronous rms / mean: sinc32 %.3g / %.3g / %.3g, "
                  "sinc16 %.3g / %.3g, linear %.3g / %.3g\n", s32.rms, s32.sync, s32.mean,
                  s16.rms, s16.sync, lin.rms, lin.sync);
    assert_true(s32.matched > 2200);
    /* "well below 1e-4 of a sample rms" and no bias that repeats with the revolution */
    assert_true(s32.rms < 3e-5);
    assert_true(s32.sync < 3e-5);
    assert_true(s16.rms < 3e-4);
    /* the linear crossing's sub-sample-phase bias: ~3e-2 sample, and part of it repeats
     * with the revolution (the phase pattern returns every 3 revolutions): the TE
     * artefact of docs/tach.md, thousands of times the sinc estimator's */
    assert_true(lin.rms > 1e-2);
    assert_true(lin.sync > 1e-3);
    assert_true(lin.sync > 1000.0 * s32.sync);
    /* the constant delay of every edge is the ringing of the neighbouring falling edges
     * (17 samples away, within the filter): tiny, and it cancels in every interval */
    assert_true(fabs(s32.mean) < 0.01);
    gb_test_train_free(&tr);
}

static void test_edges_noise_and_speed_change(void **state)
{
    (void)state;
    gb_speed_profile p = { 1800.0, 0.03, 0.7, 0.01, 1, 0.0 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    const double sigma = 0.02;   /* V on a 5 V span */
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 2.0, FS, &so, sigma, 11, &tr), GB_OK);
    precision pr = edge_precision(&tr, GB_EDGE_SINC, 32, 25);
    /* timing noise = amplitude noise / edge slope; the slope of the filtered step at its
     * midpoint is span * h(0) / norm ~ span * 0.9 per sample, and the interpolated noise
     * has about unit gain: sigma_t ~ 0.02 / 4.5 = 4.4e-3 sample */
    double predicted = sigma / (5.0 * 0.9);
    print_message("noisy edges: rms %.3g sample (predicted %.3g), %zu edges\n", pr.rms, predicted,
                  pr.matched);
    assert_true(pr.rms > 0.7 * predicted && pr.rms < 1.4 * predicted);
    gb_test_train_free(&tr);
}

/* Falling edges, duty 0.4 at 2100 rpm with a 2 % speed drift. Against the exact edge
 * times the error is the ringing of the rising edge 11.7 samples before (inside the
 * filter's 32 samples), which moves with the speed: ~3e-3 sample, a property of any
 * band-limited pulse. Against the crossing of the band-limited signal itself (the
 * reference convolution, bisected) the estimator is exact to ~1e-5 sample. */
static void test_edges_falling(void **state)
{
    (void)state;
    gb_speed_profile p = { 2100.0, 0.02, 0.7, 0.0, 1, 0.0 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    so.duty = 0.4;
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.0, 1, &tr), GB_OK);
    size_t nt = 0;
    double *truth = malloc((tr.n_edges + 2) * sizeof *truth);
    double step = 2.0 * M_PI / 25.0, t_end = (double)(tr.n - 1) / FS;
    for (double k = 0.0;; k += 1.0) {
        double a = (k + 0.4) * step;
        if (a > gb_profile_theta(&p, t_end))
            break;
        truth[nt++] = gb_profile_time_at(&p, a, 0.0, t_end);
    }
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.polarity = GB_EDGE_FALLING;
    double *t = NULL;
    size_t n = 0;
    assert_int_equal(gb_edges_detect(tr.x, tr.n, FS, &eo, &t, &n), GB_OK);
    double *err = malloc(n * sizeof *err);
    size_t m = match_errors(t, n, truth, nt, FS, err, NULL, 25);
    double mean, rms = gb_test_rms_about_mean(err, m, &mean);
    assert_true(m + 2 >= nt);
    assert_true(rms < 1e-2);
    /* the band-limited crossing of 30 edges at the detector's level (midway between the
     * levels it found: ringing moves the cluster medians by a few mV, a constant delay),
     * by bisection on the reference */
    double lo, hi;
    assert_int_equal(gb_edges_levels(tr.x, tr.n, &lo, &hi), GB_OK);
    const double level = 0.5 * (lo + hi);
    gsl_integration_workspace *ws = gsl_integration_workspace_alloc(1000);
    ref_filter f = { 0.45, 1.0 };
    f.norm = ref_integral(&f, -GB_PULSE_SYNTH_HALF_LENGTH, GB_PULSE_SYNTH_HALF_LENGTH, ws);
    double worst = 0.0;
    for (size_t i = 100; i < 400; i += 10) {
        double a = t[i] * FS - 0.3, b = t[i] * FS + 0.3;
        for (int it = 0; it < 45; it++) {
            double mid = 0.5 * (a + b);
            if (ref_sample(&p, 25, 0.4, 0.0, 5.0, &f, mid, ws) > level)
                a = mid;
            else
                b = mid;
        }
        worst = fmax(worst, fabs(t[i] * FS - 0.5 * (a + b)));
    }
    print_message("falling edges: rms %.3g sample vs exact edges (neighbour ringing), max %.3g "
                  "vs the band-limited crossing at %.6f V\n", rms, worst, level);
    assert_true(worst < 5e-5);
    gsl_integration_workspace_free(ws);
    free(err);
    free(t);
    free(truth);
    gb_test_train_free(&tr);
}

static void test_edges_hysteresis_rejects_chatter(void **state)
{
    (void)state;
    /* slow edges (cut-off 0.02 Nyquist: rise over ~30 samples) with noise chatter across
     * the threshold; hysteresis keeps one edge per pulse */
    gb_speed_profile p = gb_profile_steady(300.0);
    p.phase0 = 0.3;   /* no edge right at t = 0, where no detector can arm */
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 8);
    so.bandwidth = 0.02;
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.1, 5, &tr), GB_OK);
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.method = GB_EDGE_LINEAR;
    double *t = NULL;
    size_t n = 0;
    assert_int_equal(gb_edges_detect(tr.x, tr.n, FS, &eo, &t, &n), GB_OK);
    assert_int_equal(n, tr.n_edges);
    free(t);
    eo.hysteresis = 0.0;
    assert_int_equal(gb_edges_detect(tr.x, tr.n, FS, &eo, &t, &n), GB_OK);
    assert_true(n > tr.n_edges);
    free(t);
    gb_test_train_free(&tr);
}

static void test_edges_given_threshold(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(1800.0);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 1.0, FS, &so, 0.0, 1, &tr), GB_OK);
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.threshold = 1.5;   /* off centre: a constant delay, the intervals stay exact */
    double *t = NULL;
    size_t n = 0;
    assert_int_equal(gb_edges_detect(tr.x, tr.n, FS, &eo, &t, &n), GB_OK);
    double *err = malloc(n * sizeof *err);
    size_t m = match_errors(t, n, tr.edges, tr.n_edges, FS, err, NULL, 25);
    double mean, rms = gb_test_rms_about_mean(err, m, &mean);
    assert_true(m > 700);
    assert_true(mean < -0.05);   /* a lower threshold is crossed earlier */
    assert_true(rms < 3e-5);
    free(err);
    free(t);
    gb_test_train_free(&tr);
}

static void test_edges_levels(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(1800.0);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    so.low = 0.5;
    so.high = 4.5;
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 0.5, FS, &so, 0.02, 3, &tr), GB_OK);
    double lo, hi;
    assert_int_equal(gb_edges_levels(tr.x, tr.n, &lo, &hi), GB_OK);
    assert_close(lo, 0.5, 0.01, 0.0);
    assert_close(hi, 4.5, 0.01, 0.0);
    /* a rare huge spike does not move the levels */
    tr.x[1000] = 1000.0;
    tr.x[2000] = -300.0;
    assert_int_equal(gb_edges_levels(tr.x, tr.n, &lo, &hi), GB_OK);
    assert_close(lo, 0.5, 0.01, 0.0);
    assert_close(hi, 4.5, 0.01, 0.0);
    gb_test_train_free(&tr);
}

static void test_edges_failures(void **state)
{
    (void)state;
    enum { N = 4096 };
    static double x[N];
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    double *t = (double *)1;
    size_t n = 7;
    /* constant channel */
    for (int i = 0; i < N; i++)
        x[i] = 2.5;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EDATA);
    assert_null(t);
    assert_int_equal(n, 0);
    assert_non_null(strstr(gb_error_message(), "constant"));
    /* noise, not pulses */
    gb_test_rng r;
    gb_test_rng_seed(&r, 9);
    for (int i = 0; i < N; i++)
        x[i] = gb_test_rng_normal(&r);
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "two distinct levels"));
    /* NaN */
    for (int i = 0; i < N; i++)
        x[i] = (i / 50) % 2 ? 5.0 : 0.0;
    x[777] = NAN;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "777"));
    x[777] = INFINITY;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EDATA);
    x[777] = 5.0;
    /* one rising step: no falling edge */
    for (int i = 0; i < N; i++)
        x[i] = i < N / 2 ? 0.0 : 5.0;
    eo.polarity = GB_EDGE_FALLING;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EDATA);
    eo.polarity = GB_EDGE_RISING;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_OK);
    assert_int_equal(n, 1);
    free(t);
    /* bad options */
    eo.hysteresis = 0.5;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EINVAL);
    eo.hysteresis = -0.1;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EINVAL);
    gb_edge_options_init(&eo);
    eo.sinc_half_width = 3;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EINVAL);
    eo.sinc_half_width = 65;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EINVAL);
    gb_edge_options_init(&eo);
    eo.threshold = INFINITY;
    assert_int_equal(gb_edges_detect(x, N, FS, &eo, &t, &n), GB_EINVAL);
    gb_edge_options_init(&eo);
    assert_int_equal(gb_edges_detect(x, N, 0.0, &eo, &t, &n), GB_EINVAL);
    assert_int_equal(gb_edges_detect(x, N, NAN, &eo, &t, &n), GB_EINVAL);
    assert_int_equal(gb_edges_detect(x, 1, FS, &eo, &t, &n), GB_EDATA);
    assert_int_equal(gb_edges_detect(x, N, FS, NULL, &t, &n), GB_EINVAL);
}

/* a source over x[] that serves windows through a copy (as a file's reader does) */
typedef struct copy_src {
    const double *x;
    double *buf;
} copy_src;

static const double *copy_window(void *ctx, size_t a, size_t b)
{
    copy_src *c = ctx;
    memcpy(c->buf, c->x + a, (b - a) * sizeof *c->buf);
    return c->buf;
}

/* The crossings are timed on several threads (gb_threads, from 256 crossings a
 * window on): 1, 2 and 3 threads give the same edges to the bit, rising and falling,
 * the whole channel and window by window (a source), on a noisy 12 s train of 9000
 * edges with a drifting speed. */
static void test_edges_threads_same_bits(void **state)
{
    (void)state;
    gb_speed_profile p = { 1800.0, 0.05, 0.4, 0.02, 1, 0.0 };
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 12.0, FS, &so, 0.05, 5, &tr), GB_OK);
    double *buf = malloc(tr.n * sizeof *buf);
    assert_non_null(buf);
    copy_src cs = { tr.x, buf };
    gb_sample_source src = { .length = tr.n, .data = NULL, .window = copy_window, .ctx = &cs };
    for (int pol = 0; pol < 2; pol++) {
        gb_edge_options eo;
        gb_edge_options_init(&eo);
        eo.polarity = pol == 0 ? GB_EDGE_RISING : GB_EDGE_FALLING;
        double *one = NULL, *won = NULL;
        size_t n1 = 0, w1 = 0;
        int whole = 0;
        int saved = gb_threads_set(1);
        assert_int_equal(gb_edges_detect(tr.x, tr.n, FS, &eo, &one, &n1), GB_OK);
        assert_int_equal(gb_edges_detect_source(&src, 0, tr.n, FS, &eo, &won, &w1, &whole), GB_OK);
        assert_int_equal(whole, 0);
        assert_true(n1 > 8900 && n1 < 9100);
        assert_int_equal(w1, n1);
        assert_memory_equal(won, one, n1 * sizeof *one);
        for (int t = 2; t <= 3; t++) {
            gb_threads_set(t);
            double *many = NULL, *wmany = NULL;
            size_t nm = 0, wm = 0;
            assert_int_equal(gb_edges_detect(tr.x, tr.n, FS, &eo, &many, &nm), GB_OK);
            assert_int_equal(gb_edges_detect_source(&src, 0, tr.n, FS, &eo, &wmany, &wm, &whole), GB_OK);
            assert_int_equal(nm, n1);
            assert_int_equal(wm, n1);
            if (memcmp(many, one, n1 * sizeof *one) != 0 || memcmp(wmany, one, n1 * sizeof *one) != 0)
                fail_msg("polarity %d: %d threads time other edges than one", pol, t);
            free(many);
            free(wmany);
        }
        gb_threads_set(saved);
        free(one);
        free(won);
    }
    free(buf);
    gb_test_train_free(&tr);
}

/* The threshold crossings are searched on several threads too, in segments of at least
 * 128 Ki samples, each from the disarmed state and joined in order (edges.c,
 * search_crossings): slow, chattering edges with hysteresis (where the state at a
 * segment's start matters), at lengths that put the segments' starts at many phases of
 * the pulses, armed and disarmed: 2, 3 and 4 threads find the same edges as one. */
static void test_edges_search_segments_same_bits(void **state)
{
    (void)state;
    gb_speed_profile p = gb_profile_steady(300.0);
    p.phase0 = 0.3;
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 8);
    so.bandwidth = 0.02;
    gb_test_train tr;
    assert_int_equal(gb_test_pulse_train(&p, 24.0, FS, &so, 0.1, 5, &tr), GB_OK);
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.method = GB_EDGE_LINEAR;
    int saved = gb_threads_set(1);
    size_t checked = 0;
    for (size_t cut = 0; cut < 40; cut++) {
        /* 24 s = 614400 samples; shorter by up to 39 * 997 samples */
        const size_t n = tr.n - cut * 997;
        gb_threads_set(1);
        double *one = NULL;
        size_t n1 = 0;
        assert_int_equal(gb_edges_detect(tr.x, n, FS, &eo, &one, &n1), GB_OK);
        assert_true(n1 > 800);   /* 40 pulses a second */
        for (int t = 2; t <= 4; t++) {
            gb_threads_set(t);
            double *many = NULL;
            size_t nm = 0;
            assert_int_equal(gb_edges_detect(tr.x, n, FS, &eo, &many, &nm), GB_OK);
            if (nm != n1 || memcmp(many, one, n1 * sizeof *one) != 0)
                fail_msg("%zu samples: %d threads find %zu edges, one thread %zu (or other times)", n, t, nm, n1);
            free(many);
            checked++;
        }
        free(one);
    }
    assert_int_equal(checked, 120);
    gb_threads_set(saved);
    gb_test_train_free(&tr);
}

int main(void)
{
    gsl_set_error_handler_off();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_synth_matches_slow_reference),
        cmocka_unit_test(test_synth_edge_times_exact),
        cmocka_unit_test(test_synth_stripes_duty_levels),
        cmocka_unit_test(test_synth_negative_rotation_mirrors),
        cmocka_unit_test(test_synth_failures),
        cmocka_unit_test(test_edges_sinc_precision_no_phase_bias),
        cmocka_unit_test(test_edges_noise_and_speed_change),
        cmocka_unit_test(test_edges_falling),
        cmocka_unit_test(test_edges_hysteresis_rejects_chatter),
        cmocka_unit_test(test_edges_given_threshold),
        cmocka_unit_test(test_edges_levels),
        cmocka_unit_test(test_edges_failures),
        cmocka_unit_test(test_edges_threads_same_bits),
        cmocka_unit_test(test_edges_search_segments_same_bits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
