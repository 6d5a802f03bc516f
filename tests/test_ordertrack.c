/* Order tracking with known answers (docs/ordertrack.md):
 * - gb_cot_track on angle-domain signals of known orders (integer and 3.57), the leakage
 *   bound of the Hann window, phases relative to the first angle, its refusals;
 * - the Vold-Kalman filter on a stationary tone against its closed-form response
 *   H = 1 / (1 + r^2 (2 sin(pi df / fs))^(2p)) (-3 dB at half the bandwidth), on two
 *   orders of different shafts crossing in frequency (coupled: both kept; one alone:
 *   the other leaks in), its refusals;
 * - gb_ordertrack_run over a synthesised run-up recording (a 25 ppr pulse tach from
 *   gb_pulse_synthesize, 600 -> 3000 rpm in 8 s): chirped orders of known amplitude and
 *   phase, a fractional order, an order through an SDOF resonance (closed form away
 *   from it, and the resonance speed), two close orders by VK; one thread and two give
 *   the same bits; the refusals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/ordertrack.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0
#define DUR 8.0
#define F0 10.0            /* shaft Hz at t = 0 (600 rpm) */
#define F1 50.0            /* at t = DUR (3000 rpm) */
#define FN 120.0           /* the SDOF resonance of channel res, crossed by order 4 at 1800 rpm */
#define ZETA 0.05

static double theta_of(double t) { return 2.0 * M_PI * (F0 * t + 0.5 * (F1 - F0) / DUR * t * t); }
static double shaft_hz(double t) { return F0 + (F1 - F0) / DUR * t; }
static double complex sdof(double f)
{
    double r = f / FN;
    return 1.0 / (1.0 - r * r + 2.0 * I * ZETA * r);
}
static double wrap(double a) { return remainder(a, 2.0 * M_PI); }

/* acc: orders 1, 2, 3.57 of known amplitude and phase */
static const double ACC_K[3] = { 1.0, 2.0, 3.57 }, ACC_A[3] = { 1.0, 0.5, 0.25 }, ACC_PHI[3] = { 0.3, -0.4, 1.0 };

static gb_recording *make_runup(void)
{
    const size_t n = (size_t)(DUR * FS);
    const double theta_rate = 5000.0;
    const size_t nth = (size_t)(DUR * theta_rate) + 10;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    assert_non_null(th);
    assert_non_null(x);
    for (size_t k = 0; k < nth; k++)
        th[k] = theta_of((double)k / theta_rate);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    assert_int_equal(gb_pulse_synthesize(th, nth, theta_rate, x, n, FS, &so, NULL, NULL), GB_OK);
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    assert_int_equal(gb_recording_add(rec, "tach", "V", FS, x, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 0, 25), GB_OK);
    for (size_t i = 0; i < n; i++) {
        double a = theta_of((double)i / FS);
        x[i] = 0.0;
        for (int j = 0; j < 3; j++)
            x[i] += ACC_A[j] * cos(ACC_K[j] * a + ACC_PHI[j]);
    }
    assert_int_equal(gb_recording_add(rec, "acc", "m/s2", FS, x, n), GB_OK);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS, a = theta_of(t);
        double complex h = sdof(4.0 * shaft_hz(t));
        x[i] = cabs(h) * cos(4.0 * a + carg(h)) + 0.3 * cos(a);
    }
    assert_int_equal(gb_recording_add(rec, "res", "m/s2", FS, x, n), GB_OK);
    for (size_t i = 0; i < n; i++) {
        double a = theta_of((double)i / FS);
        x[i] = cos(3.57 * a) + 0.5 * cos(3.75 * a + 0.5);
    }
    assert_int_equal(gb_recording_add(rec, "close", "m/s2", FS, x, n), GB_OK);
    free(th);
    free(x);
    return rec;
}

static int setup(void **state)
{
    *state = make_runup();
    return *state == NULL;
}

static int teardown(void **state)
{
    gb_recording_destroy(*state);
    return 0;
}

/* ---- computed order tracking on arrays ------------------------------------------------- */
static void test_cot_known_orders(void **state)
{
    const size_t R = 40, S = 64;
    double *y = malloc(R * S * sizeof *y);
    assert_non_null(y);
    const double k[4] = { 1.0, 2.0, 3.57, 5.0 }, a[4] = { 1.0, 0.5, 0.25, 0.0 }, phi[4] = { 0.3, -0.4, 1.0, 0.0 };
    gb_cot_options o;
    gb_cot_options_init(&o);
    assert_int_equal(o.window_revs, 8);
    assert_int_equal(o.hop_revs, 4);
    size_t nw = 0;
    assert_int_equal(gb_cot_window_count(R, &o, &nw), GB_OK);
    assert_int_equal(nw, (R - 8) / 4 + 1);
    double amp[9 * 4], ph[9 * 4];
    /* integer orders alone: exact (the Hann window over whole revolutions leaks nothing
     * from one integer order into another when W >= 2) */
    for (size_t i = 0; i < R * S; i++) {
        double th = 2.0 * M_PI * (double)i / (double)S;
        y[i] = a[0] * cos(k[0] * th + phi[0]) + a[1] * cos(k[1] * th + phi[1]);
    }
    assert_int_equal(gb_cot_track(y, R, S, k, 4, &o, amp, ph), GB_OK);
    for (size_t w = 0; w < nw; w++) {
        assert_close(amp[w * 4 + 0], 1.0, 1e-12, 0);
        assert_close(amp[w * 4 + 1], 0.5, 1e-12, 0);
        assert_close(amp[w * 4 + 3], 0.0, 1e-12, 0);
        assert_close(wrap(ph[w * 4 + 0] - phi[0]), 0.0, 1e-12, 0);
        assert_close(wrap(ph[w * 4 + 1] - phi[1]), 0.0, 1e-12, 0);
    }
    /* with the fractional order 3.57: its leakage into order 2 (1.57 orders = 12.6 bins
     * away at W = 8) is the Hann kernel there, below 2e-4 of its amplitude; into 3.57
     * from order 2 likewise (0.5 x 2e-4); and the phase of 3.57 is the same in every
     * window (the windows' start angles are whole revolutions apart: k 2 pi w hop) */
    for (size_t i = 0; i < R * S; i++) {
        double th = 2.0 * M_PI * (double)i / (double)S;
        y[i] = 0.0;
        for (int j = 0; j < 3; j++)
            y[i] += a[j] * cos(k[j] * th + phi[j]);
    }
    assert_int_equal(gb_cot_track(y, R, S, k, 4, &o, amp, ph), GB_OK);
    for (size_t w = 0; w < nw; w++) {
        for (int j = 0; j < 3; j++) {
            assert_close(amp[w * 4 + j], a[j], 2e-4 * 0.5 + 2e-4 * 0.25, 0);
            assert_close(wrap(ph[w * 4 + j] - phi[j]), 0.0, 1e-3, 0);
        }
        assert_true(amp[w * 4 + 3] < 2e-3 * 0.25);   /* 1.43 orders = 11.4 bins from 3.57 */
    }
    /* a window of one revolution leaks: 3.57 sits 0.43 bins... the bound is the user's to
     * choose by W; W = 16 halves the distance-to-bins ratio error again */
    o.window_revs = 16;
    o.hop_revs = 16;
    assert_int_equal(gb_cot_window_count(R, &o, &nw), GB_OK);
    assert_int_equal(nw, 2);
    assert_int_equal(gb_cot_track(y, R, S, k, 3, &o, amp, NULL), GB_OK);
    assert_close(amp[2], 0.25, 2e-5, 0);
    /* times and speeds of the windows: a grid at 2 rev/s from t = 1 s */
    double *tq = malloc(R * S * sizeof *tq), ts[2], rpm[2];
    assert_non_null(tq);
    for (size_t i = 0; i < R * S; i++)
        tq[i] = 1.0 + (double)i / (double)S / 2.0;
    assert_int_equal(gb_cot_window_times(tq, R, S, &o, ts, rpm), GB_OK);
    assert_close(ts[0], 1.0 + 8.0 / 2.0, 1e-12, 0);
    assert_close(ts[1], 1.0 + 24.0 / 2.0, 1e-12, 0);
    assert_close(rpm[0], 120.0, 1e-9, 0);
    /* a constant part does not leak into a low order (each window's mean is removed): a
     * current of 2.45 plus 0.01 at order 1.3, windows of 2 revolutions. Without the mean
     * removed the window's main lobe, 2.6 bins from the order, reads 0.09 to 0.11 there
     * (numpy); with it, within 1 % (the tone's own image at 5.2 bins and its small share
     * of the mean) */
    {
        gb_cot_options o2;
        gb_cot_options_init(&o2);
        o2.window_revs = 2;
        o2.hop_revs = 1;
        for (size_t i = 0; i < R * S; i++)
            y[i] = 2.45 + 0.01 * cos(1.3 * 2.0 * M_PI * (double)i / (double)S + 0.7);
        const double k1 = 1.3;
        double a1[40];
        assert_int_equal(gb_cot_track(y, R, S, &k1, 1, &o2, a1, NULL), GB_OK);
        for (size_t w = 0; w < R - 1; w++)
            assert_close(a1[w], 0.01, 1e-4, 0);
    }
    free(tq);
    free(y);
}

static void test_cot_refusals(void **state)
{
    const size_t R = 10, S = 16;
    double y[160] = { 0 }, amp[8], k;
    gb_cot_options o;
    gb_cot_options_init(&o);
    k = 0.0;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "order 0 is not in (0, S/2 = 8)"));
    k = -1.0;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EINVAL);
    k = 8.0;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EINVAL);
    k = 2.0;
    o.window_revs = 11;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "do not hold one window of 11"));
    o.window_revs = 4;
    o.hop_revs = 5;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "hop of 5"));
    o.hop_revs = 2;
    y[17] = NAN;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "angle sample 17"));
    assert_int_equal(gb_cot_track(y, R, 15, &k, 1, &o, amp, NULL), GB_EINVAL);   /* odd S */
    /* an order inside the window's main lobe around 0 (below 2/W = 0.25 for W = 8) */
    y[17] = 0.0;
    k = 0.2;
    o.window_revs = 8;
    o.hop_revs = 4;
    assert_int_equal(gb_cot_track(y, R, S, &k, 1, &o, amp, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "main lobe"));
    assert_non_null(strstr(gb_error_message(), "--window-revs 10 or more"));
}

/* ---- Vold-Kalman on arrays ---------------------------------------------------------------- */
/* one order at 50 Hz, a tone df away: the envelope's amplitude in the middle of the record
 * against the closed form; no image (the analytic data equation), so the agreement is
 * what the numerics leave */
static double vk_tone(int p, double bw, double df, double *phase_err)
{
    const size_t n = 1u << 17;
    const double f0 = 50.0;
    double *th = malloc(n * sizeof *th), *y = malloc(n * sizeof *y), *a = malloc(n * sizeof *a),
           *ph = malloc(n * sizeof *ph);
    assert_true(th != NULL && y != NULL && a != NULL && ph != NULL);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        th[i] = 2.0 * M_PI * f0 * t;
        y[i] = 2.0 * cos(2.0 * M_PI * (f0 + df) * t + 0.4);
    }
    gb_vk_options o;
    gb_vk_options_init(&o);
    o.filter_order = p;
    o.bandwidth = bw;
    const double *rows[1] = { th };
    gb_vold_kalman *vk = gb_vold_kalman_create(rows, 1, n, FS, &o);
    assert_non_null(vk);
    assert_int_equal(gb_vold_kalman_orders(vk), 1);
    assert_int_equal(gb_vold_kalman_length(vk), n);
    double *ra[1] = { a }, *rp[1] = { ph };
    assert_int_equal(gb_vold_kalman_execute(vk, y, NULL, ra, rp, NULL), GB_OK);
    const size_t mid = n / 2;
    /* the tone's phase relative to the order's at mid: 2 pi df t + 0.4 (H is real) */
    *phase_err = wrap(ph[mid] - (2.0 * M_PI * df * (double)mid / FS + 0.4));
    double got = a[mid] / 2.0;
    gb_vold_kalman_destroy(vk);
    free(th);
    free(y);
    free(a);
    free(ph);
    return got;
}

static void test_vk_stationary_closed_form(void **state)
{
    const struct { int p; double bw; } cases[] = { { 1, 2.0 }, { 2, 20.0 }, { 3, 200.0 } };
    for (size_t c = 0; c < 3; c++) {
        const int p = cases[c].p;
        const double bw = cases[c].bw, r2 = gb_vk_weight(bw, FS, p);
        const double dfs[4] = { 0.0, bw / 4.0, bw / 2.0, bw };
        for (int j = 0; j < 4; j++) {
            double pe, got = vk_tone(p, bw, dfs[j], &pe);
            double h = 1.0 / (1.0 + r2 * pow(2.0 * sin(M_PI * dfs[j] / FS), 2.0 * p));
            assert_close(got, h, 1e-5, 0);
            assert_close(pe, 0.0, 1e-4, 0);
        }
        /* -3 dB at half the bandwidth, by the definition of r */
        assert_close(1.0 / (1.0 + r2 * pow(2.0 * sin(M_PI * bw / 2.0 / FS), 2.0 * p)), M_SQRT1_2, 1e-12, 0);
    }
}

/* two orders of two shafts crossing in frequency: order 1 of a shaft sweeping 20 -> 100 Hz
 * in 4 s and a 60 Hz tone (a shaft at constant speed); crossing at t = 2 s */
static void test_vk_crossing_orders(void **state)
{
    const size_t n = (size_t)(4.0 * FS);
    double *th1 = malloc(n * sizeof *th1), *th2 = malloc(n * sizeof *th2), *y = malloc(n * sizeof *y);
    double *a1 = malloc(n * sizeof *a1), *a2 = malloc(n * sizeof *a2), *w1 = malloc(n * sizeof *w1);
    assert_true(th1 && th2 && y && a1 && a2 && w1);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        th1[i] = 2.0 * M_PI * (20.0 * t + 10.0 * t * t);
        th2[i] = 2.0 * M_PI * 60.0 * t;
        y[i] = 1.0 * cos(th1[i] + 0.2) + 0.5 * cos(th2[i] - 0.7);
    }
    gb_vk_options o;
    gb_vk_options_init(&o);
    o.bandwidth = 2.0;
    const double *rows[2] = { th1, th2 };
    gb_vold_kalman *vk = gb_vold_kalman_create(rows, 2, n, FS, &o);
    assert_non_null(vk);
    double *ra[2] = { a1, a2 }, *rw[2] = { w1, NULL };
    double *env1 = malloc(2 * n * sizeof *env1), *re[2] = { env1, NULL };
    assert_non_null(env1);
    assert_int_equal(gb_vold_kalman_execute(vk, y, re, ra, NULL, rw), GB_OK);
    double worst_away = 0.0, worst_cross = 0.0, worst_wave = 0.0;
    for (size_t i = (size_t)(0.5 * FS); i < (size_t)(3.5 * FS); i++) {
        double t = (double)i / FS, e = fmax(fabs(a1[i] - 1.0), fabs(a2[i] / 0.5 - 1.0));
        if (fabs(t - 2.0) > 0.5) {   /* more than 10 Hz (5 bandwidths) apart */
            worst_away = fmax(worst_away, e);
            worst_wave = fmax(worst_wave, fabs(w1[i] - cos(th1[i] + 0.2)));
        } else {
            worst_cross = fmax(worst_cross, e);
        }
        /* the envelope and the amplitude agree */
        assert_close(2.0 * hypot(env1[2 * i], env1[2 * i + 1]), a1[i], 1e-12, 0);
    }
    print_message("vk crossing: away %.2e, through the crossing %.2e, waveform %.2e\n", worst_away, worst_cross,
                  worst_wave);
    assert_true(worst_away < 0.01);
    assert_true(worst_wave < 0.01);
    /* coupled, the two stay apart even where they share the frequency */
    assert_true(worst_cross < 0.05);
    gb_vold_kalman_destroy(vk);
    /* order 1 alone: the tone is nobody's, and at the crossing it is taken for order 1 */
    vk = gb_vold_kalman_create(rows, 1, n, FS, &o);
    assert_non_null(vk);
    assert_int_equal(gb_vold_kalman_execute(vk, y, NULL, ra, NULL, NULL), GB_OK);
    double leak = 0.0;
    for (size_t i = (size_t)(1.8 * FS); i < (size_t)(2.2 * FS); i++)
        leak = fmax(leak, fabs(a1[i] - 1.0));
    print_message("vk order 1 alone through the crossing: %.2e\n", leak);
    assert_true(leak > 0.1);
    gb_vold_kalman_destroy(vk);
    free(th1);
    free(th2);
    free(y);
    free(a1);
    free(a2);
    free(w1);
    free(env1);
}


/* p = 1 is solved by the block recursion (docs/ordertrack.md "The block form"): its
 * solution x satisfies the normal equations A x = C^H z themselves, A applied here
 * directly from its definition (data term conj(c_k) c_l, first differences weighted
 * r^2), z the analytic half of tones on the FFT grid (exact: z = sum A/2 e^{i(w t +
 * phi)}), three orders of which two cross: the residual is at rounding, 1e-12 of
 * |A| |x| (a backward-stable elimination; the condition is no part of it). */
static void test_vk_block_residual(void **state)
{
    (void)state;
    const size_t n = 4000, K = 3;
    const double fs = 1000.0;
    double *th[3], *y = malloc(n * sizeof *y), *env[3];
    for (size_t k = 0; k < K; k++) {
        th[k] = malloc(n * sizeof *th[k]);
        env[k] = malloc(2 * n * sizeof *env[k]);
    }
    for (size_t i = 0; i < n; i++) {
        const double t = (double)i / fs;
        th[0][i] = 2.0 * M_PI * (40.0 * t + 10.0 * t * t);   /* 40 -> 120 Hz */
        th[1][i] = 2.0 * M_PI * 80.0 * t + 0.3;              /* crossed at 2 s */
        th[2][i] = 2.0 * M_PI * (150.0 * t - 5.0 * t * t) + 1.0;
        /* tones on the grid of n / fs = 4 s: 0.25 Hz bins */
        y[i] = 1.0 * cos(2.0 * M_PI * 80.0 * t + 0.3) + 0.5 * cos(2.0 * M_PI * 101.25 * t - 0.7) +
               0.2 * cos(2.0 * M_PI * 143.5 * t + 2.0);
    }
    gb_vk_options o;
    gb_vk_options_init(&o);
    o.bandwidth = 5.0;
    o.filter_order = 1;
    gb_vold_kalman *vk = gb_vold_kalman_create((const double *const *)th, K, n, fs, &o);
    assert_non_null(vk);
    assert_int_equal(gb_vold_kalman_execute(vk, y, env, NULL, NULL, NULL), GB_OK);
    const double r2 = gb_vk_weight(5.0, fs, 1);
    double res = 0.0, xmax = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double t = (double)i / fs;
        const double complex z = 0.5 * (1.0 * cexp(I * (2.0 * M_PI * 80.0 * t + 0.3)) +
                                        0.5 * cexp(I * (2.0 * M_PI * 101.25 * t - 0.7)) +
                                        0.2 * cexp(I * (2.0 * M_PI * 143.5 * t + 2.0)));
        double complex c[3], x[3], xp[3], xn[3];
        for (size_t k = 0; k < K; k++) {
            c[k] = cexp(I * th[k][i]);
            x[k] = env[k][2 * i] + I * env[k][2 * i + 1];
            xp[k] = i > 0 ? env[k][2 * i - 2] + I * env[k][2 * i - 1] : 0.0;
            xn[k] = i + 1 < n ? env[k][2 * i + 2] + I * env[k][2 * i + 3] : 0.0;
            xmax = fmax(xmax, cabs(x[k]));
        }
        for (size_t k = 0; k < K; k++) {
            double complex ax = 0.0;
            for (size_t l = 0; l < K; l++)
                ax += conj(c[k]) * c[l] * x[l];
            if (i > 0)
                ax += r2 * (x[k] - xp[k]);
            if (i + 1 < n)
                ax += r2 * (x[k] - xn[k]);
            res = fmax(res, cabs(ax - conj(c[k]) * z));
        }
    }
    const double norm_a = 4.0 * r2 + (double)K;
    assert_true(res < 1e-12 * norm_a * xmax);
    /* and the tracked amplitude of the order on its tone, away from the crossing */
    assert_close(2.0 * hypot(env[1][2 * 500], env[1][2 * 500 + 1]), 1.0, 0.02, 0.0);
    gb_vold_kalman_destroy(vk);
    for (size_t k = 0; k < K; k++) {
        free(th[k]);
        free(env[k]);
    }
    free(y);
}

static void test_vk_refusals(void **state)
{
    const size_t n = 1000;
    double th[1000], y[1000];
    for (size_t i = 0; i < n; i++) {
        th[i] = 2.0 * M_PI * 100.0 * (double)i / FS;
        y[i] = cos(th[i]);
    }
    const double *rows[2] = { th, th };
    gb_vk_options o;
    gb_vk_options_init(&o);
    assert_int_equal(o.filter_order, 1);
    assert_close(o.bandwidth, 2.0, 0, 0);
    o.filter_order = 2;
    assert_null(gb_vold_kalman_create(rows, 1, n, FS, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "too narrow for filter order 2"));
    o.filter_order = 4;
    assert_null(gb_vold_kalman_create(rows, 1, n, FS, &o));
    assert_non_null(strstr(gb_error_message(), "filter order 4"));
    o.filter_order = 1;
    o.bandwidth = 0.0;
    assert_null(gb_vold_kalman_create(rows, 1, n, FS, &o));
    o.bandwidth = 2.0;
    o.unit = GB_VK_PERCENT;
    o.bandwidth = 150.0;
    assert_null(gb_vold_kalman_create(rows, 1, n, FS, &o));
    o.unit = GB_VK_HZ;
    o.bandwidth = 2.0;
    assert_null(gb_vold_kalman_create(rows, 1, 2, FS, &o));   /* fewer than 2 p + 1 */
    /* an order at the Nyquist frequency */
    double fast[1000];
    for (size_t i = 0; i < n; i++)
        fast[i] = M_PI * (double)i;
    const double *frows[1] = { fast };
    assert_null(gb_vold_kalman_create(frows, 1, n, FS, &o));
    assert_non_null(strstr(gb_error_message(), "reaches fs / 2"));
    /* two orders of the same phase: not positive definite */
    assert_null(gb_vold_kalman_create(rows, 2, n, FS, &o));
    assert_int_equal(gb_error_code(), GB_EDATA);
    gb_vold_kalman *vk = gb_vold_kalman_create(rows, 1, n, FS, &o);
    assert_non_null(vk);
    y[10] = INFINITY;
    double a[1000], *ra[1] = { a };
    assert_int_equal(gb_vold_kalman_execute(vk, y, NULL, ra, NULL, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "sample 10"));
    gb_vold_kalman_destroy(vk);
    gb_vold_kalman_destroy(NULL);
    assert_true(isnan(gb_vk_weight(0.0, FS, 1)));
    assert_true(isnan(gb_vk_weight(1.0, FS, 0)));
}

/* ---- over a recording --------------------------------------------------------------------- */
static void run_options(gb_ordertrack_options *o, const double *k, size_t n, const char **ch, size_t nch)
{
    gb_ordertrack_options_init(o);
    o->chain.tach = "tach";
    o->chain.channels = ch;
    o->chain.n_channels = nch;
    o->orders = k;
    o->n_orders = n;
}

static const gb_ordertrack_channel *channel(const gb_ordertrack_result *r, const char *name)
{
    for (size_t i = 0; i < r->n_channels; i++)
        if (strcmp(r->channels[i].name, name) == 0)
            return &r->channels[i];
    fail_msg("no channel %s", name);
    return NULL;
}

static void test_run_cot(void **state)
{
    const gb_recording *rec = *state;
    const double k[4] = { 1.0, 2.0, 3.57, 4.0 };
    gb_ordertrack_options o;
    run_options(&o, k, 4, NULL, 0);
    o.cot.hop_revs = 1;
    gb_ordertrack_result *r = gb_ordertrack_run(rec, &o);
    if (r == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(r->n_channels, 3);
    assert_int_equal(r->samples_per_rev, 64);
    assert_string_equal(r->channels[0].unit, "m/s2");
    const double th0 = theta_of(r->first_edge_s);
    const gb_ordertrack_channel *acc = channel(r, "acc"), *res = channel(r, "res");
    assert_true(acc->n_points > 200);
    double worst_a = 0.0, worst_p = 0.0, worst_rpm = 0.0;
    for (size_t w = 0; w < acc->n_points; w++) {
        for (int j = 0; j < 3; j++) {
            worst_a = fmax(worst_a, fabs(acc->amplitude[w * 4 + j] / ACC_A[j] - 1.0));
            worst_p = fmax(worst_p, fabs(wrap(acc->phase[w * 4 + j] - (ACC_PHI[j] + ACC_K[j] * th0))));
        }
        worst_rpm = fmax(worst_rpm, fabs(acc->rpm[w] / (60.0 * shaft_hz(acc->time_s[w])) - 1.0));
    }
    print_message("cot acc: amplitude %.2e, phase %.2e rad, rpm %.2e\n", worst_a, worst_p, worst_rpm);
    assert_true(worst_a < 0.01);
    assert_true(worst_p < 0.01);
    assert_true(worst_rpm < 0.002);
    /* the resonance: order 4 against |H(4 f)| away from it (more than 4 half-power widths),
     * order 1 unaffected; the peak's speed from a parabola through the top three points
     * against the closed form of |H|'s peak, f = fn sqrt(1 - 2 zeta^2) */
    double worst_res = 0.0, worst_1 = 0.0;
    size_t top = 0, away = 0;
    for (size_t w = 0; w < res->n_points; w++) {
        double f4 = 4.0 * shaft_hz(res->time_s[w]);
        if (fabs(f4 - FN) > 4.0 * 2.0 * ZETA * FN) {
            worst_res = fmax(worst_res, fabs(res->amplitude[w * 4 + 3] / cabs(sdof(f4)) - 1.0));
            away++;
        }
        worst_1 = fmax(worst_1, fabs(res->amplitude[w * 4 + 0] / 0.3 - 1.0));
        if (res->amplitude[w * 4 + 3] > res->amplitude[top * 4 + 3])
            top = w;
    }
    assert_true(away > 50);
    assert_true(top > 0 && top + 1 < res->n_points);
    double y0 = res->amplitude[(top - 1) * 4 + 3], y1 = res->amplitude[top * 4 + 3], y2 = res->amplitude[(top + 1) * 4 + 3];
    double x0 = res->rpm[top - 1], x1 = res->rpm[top], x2 = res->rpm[top + 1];
    /* vertex of the parabola through the three points */
    double d0 = (y1 - y0) / (x1 - x0), d1 = (y2 - y1) / (x2 - x1), c2 = (d1 - d0) / (x2 - x0);
    double peak = 0.5 * (x0 + x1) - d0 / (2.0 * c2);
    double want = FN * sqrt(1.0 - 2.0 * ZETA * ZETA) / 4.0 * 60.0;
    print_message("cot res: order 4 away from the resonance %.2e (%zu windows), order 1 %.2e, peak at %.2f rpm "
                  "(closed form %.2f)\n", worst_res, away, worst_1, peak, want);
    assert_true(worst_res < 0.01);
    assert_true(worst_1 < 0.01);
    assert_true(fabs(peak / want - 1.0) < 0.005);
    gb_ordertrack_result_destroy(r);
}

static void test_run_vk(void **state)
{
    const gb_recording *rec = *state;
    const double k[3] = { 1.0, 2.0, 3.57 }, kc[2] = { 3.57, 3.75 };
    const char *acc[1] = { "acc" }, *close[1] = { "close" };
    for (int unit = 0; unit < 2; unit++) {
        gb_ordertrack_options o;
        run_options(&o, k, 3, acc, 1);
        o.method = GB_ORDERTRACK_VK;
        o.vk.unit = unit ? GB_VK_PERCENT : GB_VK_HZ;
        o.vk.bandwidth = unit ? 2.0 : 1.0;
        o.keep_waveforms = 1;
        gb_ordertrack_result *r = gb_ordertrack_run(rec, &o);
        if (r == NULL)
            fail_msg("%s", gb_error_message());
        const gb_ordertrack_channel *c = &r->channels[0];
        const double th0 = theta_of(r->first_edge_s);
        double worst_a = 0.0, worst_p = 0.0, worst_w = 0.0, worst_e = 0.0;
        for (size_t q = 0; q < c->n_points; q++) {
            if (c->time_s[q] < 1.0 || c->time_s[q] > DUR - 1.0)
                continue;
            for (int j = 0; j < 3; j++) {
                worst_a = fmax(worst_a, fabs(c->amplitude[q * 3 + j] / ACC_A[j] - 1.0));
                worst_p = fmax(worst_p, fabs(wrap(c->phase[q * 3 + j] - (ACC_PHI[j] + ACC_K[j] * th0))));
            }
        }
        assert_true(c->n_samples > 0 && c->waveform != NULL && c->envelope != NULL);
        for (size_t i = 0; i < c->n_samples; i++) {
            double t = (double)(c->first_sample + i) / c->sample_rate;
            if (t < 1.0 || t > DUR - 1.0)
                continue;
            worst_w = fmax(worst_w, fabs(c->waveform[2 * c->n_samples + i] - 0.25 * cos(3.57 * theta_of(t) + 1.0)));
            worst_e = fmax(worst_e, fabs(c->envelope[2 * c->n_samples + i] / 0.25 - 1.0));
        }
        print_message("vk acc (%s): amplitude %.2e, phase %.2e rad, waveform of 3.57 %.2e, envelope %.2e\n",
                      unit ? "2 %" : "1 Hz", worst_a, worst_p, worst_w, worst_e);
        assert_true(worst_e < 0.01);
        assert_true(worst_a < 0.01);
        assert_true(worst_p < 0.01);
        assert_true(worst_w < 0.01 * 0.25);
        gb_ordertrack_result_destroy(r);
    }
    /* two close orders (0.18 orders apart: 1.8 Hz at 600 rpm), coupled */
    gb_ordertrack_options o;
    run_options(&o, kc, 2, close, 1);
    o.method = GB_ORDERTRACK_VK;
    o.vk.bandwidth = 0.5;
    gb_ordertrack_result *r = gb_ordertrack_run(rec, &o);
    if (r == NULL)
        fail_msg("%s", gb_error_message());
    const gb_ordertrack_channel *c = &r->channels[0];
    double worst = 0.0;
    for (size_t q = 0; q < c->n_points; q++)
        if (c->time_s[q] > 1.0 && c->time_s[q] < DUR - 1.0)
            worst = fmax(worst, fmax(fabs(c->amplitude[q * 2] - 1.0), fabs(c->amplitude[q * 2 + 1] / 0.5 - 1.0)));
    print_message("vk close orders 3.57, 3.75: amplitude %.2e\n", worst);
    assert_true(worst < 0.01);
    gb_ordertrack_result_destroy(r);
}

static int same(const double *a, const double *b, size_t n)
{
    return (a == NULL && b == NULL) || (a != NULL && b != NULL && memcmp(a, b, n * sizeof *a) == 0);
}

static void test_threads_same_bits(void **state)
{
    const gb_recording *rec = *state;
    const double k[3] = { 1.0, 2.0, 3.57 };
    for (int m = 0; m < 2; m++) {
        gb_ordertrack_result *r[2];
        for (int t = 0; t < 2; t++) {
            gb_ordertrack_options o;
            run_options(&o, k, 3, NULL, 0);
            o.method = m ? GB_ORDERTRACK_VK : GB_ORDERTRACK_COT;
            o.keep_waveforms = 1;
            o.threads = t ? 2 : 1;
            r[t] = gb_ordertrack_run(rec, &o);
            if (r[t] == NULL)
                fail_msg("%s", gb_error_message());
        }
        assert_int_equal(r[0]->n_channels, r[1]->n_channels);
        for (size_t i = 0; i < r[0]->n_channels; i++) {
            const gb_ordertrack_channel *a = &r[0]->channels[i], *b = &r[1]->channels[i];
            assert_string_equal(a->name, b->name);
            assert_int_equal(a->n_points, b->n_points);
            assert_int_equal(a->n_samples, b->n_samples);
            assert_true(same(a->time_s, b->time_s, a->n_points));
            assert_true(same(a->rpm, b->rpm, a->n_points));
            assert_true(same(a->amplitude, b->amplitude, a->n_points * 3));
            assert_true(same(a->phase, b->phase, a->n_points * 3));
            assert_true(same(a->waveform, b->waveform, a->n_samples * 3));
            assert_true(same(a->envelope, b->envelope, a->n_samples * 3));
        }
        gb_ordertrack_result_destroy(r[0]);
        gb_ordertrack_result_destroy(r[1]);
    }
}

static void expect_refusal(const gb_recording *rec, gb_ordertrack_options *o, int code, const char *text)
{
    gb_ordertrack_result *r = gb_ordertrack_run(rec, o);
    if (r != NULL) {
        gb_ordertrack_result_destroy(r);
        fail_msg("accepted; expected '%s'", text);
    }
    assert_int_equal(gb_error_code(), code);
    if (strstr(gb_error_message(), text) == NULL)
        fail_msg("message '%s' lacks '%s'", gb_error_message(), text);
}

static void test_run_refusals(void **state)
{
    const gb_recording *rec = *state;
    const char *acc[1] = { "acc" }, *twice[2] = { "acc", "acc" }, *none[1] = { "nothere" };
    gb_ordertrack_options o;
    double k[2] = { 0.0, 1.0 };
    run_options(&o, k, 2, acc, 1);
    expect_refusal(rec, &o, GB_EINVAL, "order 0 is not positive");
    k[0] = -3.0;
    expect_refusal(rec, &o, GB_EINVAL, "order -3 is not positive");
    k[0] = 1.0;
    expect_refusal(rec, &o, GB_EINVAL, "order 1 is given twice");
    k[0] = 40.0;
    o.chain.samples_per_rev = 64;
    expect_refusal(rec, &o, GB_EINVAL, "order 40 is not below S/2 = 32");
    o.chain.samples_per_rev = 0;
    k[0] = 300.0;   /* 300 x 50 Hz = 15 kHz > 0.45 fs */
    expect_refusal(rec, &o, GB_EINVAL, "beyond the anti-alias limit 0.45 fs = 11520 Hz of channel 'acc'");
    o.method = GB_ORDERTRACK_VK;
    expect_refusal(rec, &o, GB_EINVAL, "beyond the anti-alias limit");
    o.method = GB_ORDERTRACK_COT;
    k[0] = 2.0;
    o.n_orders = 0;
    expect_refusal(rec, &o, GB_EINVAL, "no order given");
    o.n_orders = 2;
    o.chain.tach = NULL;
    expect_refusal(rec, &o, GB_EINVAL, "no reference tach channel given");
    o.chain.tach = "nothere";
    expect_refusal(rec, &o, GB_ENOTFOUND, "nothere");
    o.chain.tach = "tach";
    o.chain.channels = twice;
    o.chain.n_channels = 2;
    expect_refusal(rec, &o, GB_EINVAL, "listed twice");
    o.chain.channels = none;
    o.chain.n_channels = 1;
    expect_refusal(rec, &o, GB_ENOTFOUND, "nothere");
    o.chain.channels = acc;
    o.cot.window_revs = 1000;
    o.cot.hop_revs = 1;
    expect_refusal(rec, &o, GB_EDATA, "do not hold one window of 1000");
    o.cot.window_revs = 8;
    o.method = GB_ORDERTRACK_VK;
    o.vk.filter_order = 2;
    expect_refusal(rec, &o, GB_EINVAL, "too narrow for filter order 2");
    assert_null(gb_ordertrack_run(NULL, &o));
    gb_ordertrack_result_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cot_known_orders),
        cmocka_unit_test(test_cot_refusals),
        cmocka_unit_test(test_vk_stationary_closed_form),
        cmocka_unit_test(test_vk_crossing_orders),
        cmocka_unit_test(test_vk_block_residual),
        cmocka_unit_test(test_vk_refusals),
        cmocka_unit_test_setup_teardown(test_run_cot, setup, teardown),
        cmocka_unit_test_setup_teardown(test_run_vk, setup, teardown),
        cmocka_unit_test_setup_teardown(test_threads_same_bits, setup, teardown),
        cmocka_unit_test_setup_teardown(test_run_refusals, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
