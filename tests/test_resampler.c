/* The angle-domain resampler against known answers (docs/angle.md): a signal made of known
 * orders, sampled in time under a fluctuating speed, with non-synchronous tones and
 * noise, resampled at the exact t(theta) of a uniform angle grid (so the resampler is
 * tested alone), then TSA and orders. Also: pass-band accuracy against analytic
 * tones, anti-aliasing, what linear interpolation loses, and the failure paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "../src/dsp/dsp_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0

/* theta(t) = 2 pi f0 (t + eps / (2 pi ff) sin(2 pi ff t)): speed f0 (1 + eps cos(2 pi ff t)) */
typedef struct speed { double f0, eps, ff; } speed;

static double theta_of(const speed *sp, double t)
{
    return 2.0 * M_PI * sp->f0 * (t + sp->eps / (2.0 * M_PI * sp->ff) * sin(2.0 * M_PI * sp->ff * t));
}

static double omega_of(const speed *sp, double t)
{
    return 2.0 * M_PI * sp->f0 * (1.0 + sp->eps * cos(2.0 * M_PI * sp->ff * t));
}

/* exact t(theta) by Newton: the truth the angle grid would come from */
static double time_of(const speed *sp, double theta, double guess)
{
    double t = guess;
    for (int it = 0; it < 50; it++) {
        double dt = (theta_of(sp, t) - theta) / omega_of(sp, t);
        t -= dt;
        if (fabs(dt) < 1e-15)
            break;
    }
    return t;
}

static double *angle_grid(const speed *sp, double t0, size_t revs, size_t S, double *theta0)
{
    double *tq = malloc(revs * S * sizeof *tq);
    assert_non_null(tq);
    *theta0 = theta_of(sp, t0);
    double t = t0;
    for (size_t j = 0; j < revs * S; j++) {
        t = time_of(sp, *theta0 + 2.0 * M_PI * (double)j / (double)S, t);
        tq[j] = t;
    }
    return tq;
}

/* naive linear interpolation, for comparison */
static void linear_resample(const double *x, size_t n, const double *tq, size_t m, double *y)
{
    for (size_t i = 0; i < m; i++) {
        double p = tq[i] * FS;
        size_t k = (size_t)p;
        if (k >= n - 1)
            k = n - 2;
        double f = p - (double)k;
        y[i] = (1.0 - f) * x[k] + f * x[k + 1];
    }
}

static void tsa_orders(const double *y, size_t revs, size_t S, double *amp, double *ph)
{
    double *tsa = malloc(S * sizeof *tsa);
    assert_non_null(tsa);
    assert_int_equal(gb_tsa_compute(y, revs, S, tsa), GB_OK);
    gb_orders *o = gb_orders_create(S);
    assert_non_null(o);
    assert_int_equal(gb_orders_execute(o, tsa, amp, ph), GB_OK);
    gb_orders_destroy(o);
    free(tsa);
}

/* A few percent of speed fluctuation, orders 1, 2, 3, 200 and 400 (0.78 of S/2), and
 * optionally a 50 Hz line, a 0.37-order tone and white noise. S = 1024, 200
 * revolutions at about 20 rev/s. Fills amp[S/2] and ph[S/2] (linear: NULL skips). */
static const int KO[] = { 1, 2, 3, 200, 400 };
static const double KA[] = { 1.0, 0.3, 0.2, 0.5, 0.25 }, KPHI[] = { 0.3, -1.0, 2.0, 0.7, -2.5 };
#define ORDERS_S 1024
#define ORDERS_REVS 200

static void run_known_orders(double line, double tone, double sigma, double *amp, double *ph,
                             double *amp_linear, double *theta0)
{
    const speed sp = { 20.0, 0.03, 1.3 };
    const size_t S = ORDERS_S, revs = ORDERS_REVS;
    const size_t n = (size_t)(10.6 * FS);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 11);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS, th = theta_of(&sp, t), v = 0.0;
        for (int k = 0; k < 5; k++)
            v += KA[k] * cos(KO[k] * th + KPHI[k]);
        v += line * cos(2.0 * M_PI * 50.0 * t + 0.4) + tone * cos(0.37 * th) +
             sigma * gb_test_rng_normal(&rng);
        x[i] = v;
    }
    double *tq = angle_grid(&sp, 0.2, revs, S, theta0);
    double cutoff = gb_resampler_cutoff(S, sp.f0 * (1.0 - sp.eps));
    gb_resampler *rs = gb_resampler_create(FS, n, tq, revs * S, cutoff);
    assert_non_null(rs);
    double *y = malloc(revs * S * sizeof *y);
    assert_non_null(y);
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_OK);
    tsa_orders(y, revs, S, amp, ph);
    if (amp_linear != NULL) {
        linear_resample(x, n, tq, revs * S, y);
        tsa_orders(y, revs, S, amp_linear, NULL);
    }
    gb_resampler_destroy(rs);
    free(y);
    free(tq);
    free(x);
}

static void known_orders_under_fluctuating_speed(void **state)
{
    (void)state;
    double amp[ORDERS_S / 2], ph[ORDERS_S / 2], ampl[ORDERS_S / 2], theta0;
    /* the orders alone: only the resampler's error is left */
    run_known_orders(0.0, 0.0, 0.0, amp, ph, ampl, &theta0);
    for (int k = 0; k < 5; k++) {
        printf("clean, order %3d: %.8f (true %.3f, error %.1e; linear interpolation %.6f, error %.1e)\n",
               KO[k], amp[KO[k]], KA[k], fabs(amp[KO[k]] / KA[k] - 1.0), ampl[KO[k]],
               fabs(ampl[KO[k]] / KA[k] - 1.0));
        assert_close(amp[KO[k]], KA[k], 0, 1e-4);
        /* the grid starts at theta0, so phases are relative to it */
        double want = remainder(KPHI[k] + KO[k] * theta0, 2.0 * M_PI);
        assert_close(remainder(ph[KO[k]] - want, 2.0 * M_PI), 0.0, 1e-4, 0);
    }
    /* what linear interpolation of the same samples loses: (1 - cos w) / 6 on
     * average, 7 % at order 200 (4 kHz at 25.6 kHz), 0.4 % already at order 45 */
    double w = 2.0 * M_PI * 200.0 * 20.0 / FS;
    assert_close(ampl[200] / KA[3], 1.0 - (1.0 - cos(w)) / 6.0, 0.01, 0);
    assert_true(ampl[200] < 0.95 * KA[3]);

    /* with a 50 Hz line, a 0.37-order tone and noise: the targets, first
     * order within 0.3 % and order 200 within 0.5 %; every order within 0.1 % plus
     * four standard deviations of the noise left after the TSA, sigma sqrt(2 / (N S)) */
    const double sigma = 0.1;
    run_known_orders(0.3, 0.1, sigma, amp, ph, NULL, &theta0);
    double noise = sigma * sqrt(2.0 / (ORDERS_REVS * ORDERS_S));
    for (int k = 0; k < 5; k++)
        printf("noisy, order %3d: %.7f (true %.3f, error %.1e, noise sd %.1e)\n", KO[k], amp[KO[k]],
               KA[k], fabs(amp[KO[k]] / KA[k] - 1.0), noise / KA[k]);
    assert_close(amp[1], KA[0], 0, 3e-3);
    assert_close(amp[200], KA[3], 0, 5e-3);
    for (int k = 0; k < 5; k++)
        assert_close(amp[KO[k]], KA[k], 4.0 * noise, 1e-3);
}

/* Non-synchronous components alone (the chain is linear): the TSA leaves at most
 * amplitude / sqrt(N) of them at any order. */
static double residual_max(const speed *sp, int which, size_t revs, double amp_in)
{
    const size_t S = 512;
    double dur = (double)revs / sp->f0 * 1.1 + 0.4;
    size_t n = (size_t)(dur * FS);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 5 + (unsigned)which);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        x[i] = which == 0 ? amp_in * cos(2.0 * M_PI * 50.0 * t)
             : which == 1 ? amp_in * cos(0.37 * theta_of(sp, t))
                          : amp_in * gb_test_rng_normal(&rng);
    }
    double theta0;
    double *tq = angle_grid(sp, 0.2, revs, S, &theta0);
    gb_resampler *rs = gb_resampler_create(FS, n, tq, revs * S, gb_resampler_cutoff(S, sp->f0 * 0.9));
    assert_non_null(rs);
    double *y = malloc(revs * S * sizeof *y), amp[256];
    assert_non_null(y);
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_OK);
    tsa_orders(y, revs, S, amp, NULL);
    double mx = 0.0;
    for (size_t k = 0; k < S / 2; k++)
        mx = fmax(mx, amp[k]);
    gb_resampler_destroy(rs);
    free(y);
    free(tq);
    free(x);
    return mx;
}

static void non_synchronous_components_average_out(void **state)
{
    (void)state;
    const speed sp = { 20.0, 0.03, 1.3 };
    const char *what[] = { "50 Hz line", "0.37-order tone", "white noise" };
    for (int which = 0; which < 3; which++) {
        for (size_t revs = 25; revs < 400; revs = 4 * revs - 1) {
            double r = residual_max(&sp, which, revs, 1.0);
            printf("%-16s N = %3zu: largest order left %.2e (1/sqrt(N) = %.2e)\n", what[which], revs,
                   r, 1.0 / sqrt((double)revs));
            assert_true(r <= 1.0 / sqrt((double)revs));
        }
    }
}

/* Pass band: tones at known frequencies read at irregular times against the analytic
 * value; errors within 1e-4 of the amplitude up to 0.45 fs without anti-aliasing and
 * up to the cut-off with it. */
static double tone_error(double f_rel, double cutoff_hz, double *linear_err, double *peak)
{
    const size_t n = 40000, m = 20000;
    double *x = malloc(n * sizeof *x), *tq = malloc(m * sizeof *tq), *y = malloc(m * sizeof *y);
    assert_non_null(x);
    assert_non_null(tq);
    assert_non_null(y);
    double w = 2.0 * M_PI * f_rel * FS;
    for (size_t i = 0; i < n; i++)
        x[i] = cos(w * (double)i / FS + 0.3);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 3);
    double t0 = 0.1 * (double)n / FS, t1 = 0.9 * (double)n / FS;
    for (size_t i = 0; i < m; i++)
        tq[i] = t0 + (t1 - t0) * ((double)i + gb_test_rng_uniform(&rng)) / (double)m;
    gb_resampler *rs = gb_resampler_create(FS, n, tq, m, cutoff_hz);
    assert_non_null(rs);
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_OK);
    double err = 0.0, pk = 0.0;
    for (size_t i = 0; i < m; i++) {
        err = fmax(err, fabs(y[i] - cos(w * tq[i] + 0.3)));
        pk = fmax(pk, fabs(y[i]));
    }
    if (peak != NULL)
        *peak = pk;
    if (linear_err != NULL) {
        linear_resample(x, n, tq, m, y);
        double e = 0.0;
        for (size_t i = 0; i < m; i++)
            e = fmax(e, fabs(y[i] - cos(w * tq[i] + 0.3)));
        *linear_err = e;
    }
    gb_resampler_destroy(rs);
    free(x);
    free(tq);
    free(y);
    return err;
}

static void pass_band_is_flat(void **state)
{
    (void)state;
    double worst = 0.0;
    for (double f = 0.0; f <= 0.4501; f += 0.025) {
        double lin;
        double e = tone_error(f, 0.0, &lin, NULL);
        printf("no anti-alias, f = %.3f fs: max error %.2e (linear interpolation %.2e)\n", f, e, lin);
        worst = fmax(worst, e);
    }
    assert_true(worst < 1e-4);
    /* with the anti-alias filter at 0.3 fs: flat to the cut-off ... */
    double cut = 0.3 * FS;
    worst = 0.0;
    for (double f = 0.0; f <= 0.3001; f += 0.025) {
        double e = tone_error(f, cut, NULL, NULL);
        printf("cut-off 0.3 fs, f = %.3f fs: max error %.2e\n", f, e);
        worst = fmax(worst, e);
    }
    assert_true(worst < 1e-4);
    /* ... and 100 dB down beyond cut-off / 0.9 (the output is then just the error) */
    for (double f = 0.34; f <= 0.5; f += 0.04) {
        double pk;
        tone_error(f, cut, NULL, &pk);
        printf("cut-off 0.3 fs, f = %.3f fs (stop band): output %.2e of the amplitude\n", f, pk);
        assert_true(pk < 1e-5);
    }
}

/* An order above S/2 must not fold into the spectrum: order 560 at S = 1024 folds
 * onto order 464 when nothing filters it (as the unfiltered run shows), and stays
 * below 1 % of its amplitude with the cut-off of gb_resampler_cutoff. */
static void no_order_above_half_s_aliases(void **state)
{
    (void)state;
    const speed sp = { 20.0, 0.03, 1.3 };
    const size_t S = 1024, revs = 40;
    const size_t n = (size_t)(2.6 * FS);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    for (size_t i = 0; i < n; i++)
        x[i] = cos(560.0 * theta_of(&sp, (double)i / FS)) + 0.5 * cos(3.0 * theta_of(&sp, (double)i / FS));
    double theta0;
    double *tq = angle_grid(&sp, 0.2, revs, S, &theta0);
    double *y = malloc(revs * S * sizeof *y), amp[512];
    assert_non_null(y);
    for (int filtered = 0; filtered < 2; filtered++) {
        double cutoff = filtered ? gb_resampler_cutoff(S, sp.f0 * (1.0 - sp.eps)) : 0.0;
        gb_resampler *rs = gb_resampler_create(FS, n, tq, revs * S, cutoff);
        assert_non_null(rs);
        assert_int_equal(gb_resampler_execute(rs, x, y), GB_OK);
        tsa_orders(y, revs, S, amp, NULL);
        double worst = 0.0;
        for (size_t k = 1; k < S / 2; k++)
            if (k != 3)
                worst = fmax(worst, amp[k]);
        printf("%s: order 464 = %.2e, largest other = %.2e, order 3 = %.6f\n",
               filtered ? "anti-aliased" : "unfiltered", amp[464], worst, amp[3]);
        if (filtered)
            assert_true(worst < 0.01);
        else
            assert_close(amp[464], 1.0, 0.01, 0);
        assert_close(amp[3], 0.5, 0, 1e-4);
        gb_resampler_destroy(rs);
    }
    free(y);
    free(tq);
    free(x);
}

/* A constant stays exactly constant up to both ends (unit DC gain, even reflection);
 * running twice, or another signal in between, gives the same bits. */
static void ends_and_repeatability(void **state)
{
    (void)state;
    const size_t n = 5000, m = 3001;
    double *x = malloc(n * sizeof *x), *z = malloc(n * sizeof *z), *tq = malloc(m * sizeof *tq);
    double *y1 = malloc(m * sizeof *y1), *y2 = malloc(m * sizeof *y2);
    assert_non_null(x);
    assert_non_null(z);
    assert_non_null(tq);
    assert_non_null(y1);
    assert_non_null(y2);
    double t_end = (double)(n - 1) / FS;
    for (size_t i = 0; i < m; i++)
        tq[i] = t_end * (double)i / (double)(m - 1);
    for (size_t i = 0; i < n; i++) {
        x[i] = 2.5;
        z[i] = sin(0.01 * (double)i) + (double)(i % 7);
    }
    gb_resampler *rs = gb_resampler_create(FS, n, tq, m, 0.2 * FS);
    assert_non_null(rs);
    assert_int_equal(gb_resampler_execute(rs, x, y1), GB_OK);
    for (size_t i = 0; i < m; i++)
        assert_close(y1[i], 2.5, 1e-12, 0);
    assert_int_equal(gb_resampler_execute(rs, z, y1), GB_OK);
    assert_int_equal(gb_resampler_execute(rs, x, y2), GB_OK);
    assert_int_equal(gb_resampler_execute(rs, z, y2), GB_OK);
    assert_memory_equal(y1, y2, m * sizeof *y1);
    gb_resampler_destroy(rs);
    gb_resampler_destroy(NULL);
    free(x);
    free(z);
    free(tq);
    free(y1);
    free(y2);
}

static void cutoff_and_margin(void **state)
{
    (void)state;
    assert_close(gb_resampler_cutoff(1024, 20.0), 0.45 * 1024 * 20.0, 0, 1e-15);
    assert_close(gb_resampler_cutoff(1024, 0.0), 0.0, 0, 0);
    assert_close(gb_resampler_cutoff(1024, NAN), 0.0, 0, 0);
    double m_none = gb_resampler_margin(FS, 0.0), m_aa = gb_resampler_margin(FS, 9000.0);
    assert_true(m_none > 0.0 && m_none < 0.01);
    assert_true(m_aa > m_none && m_aa < 0.05);
    assert_true(isnan(gb_resampler_margin(-1.0, 0.0)));
    assert_int_equal(gb_error_code(), GB_EINVAL);
}

/* Every sample is checked, also those no block reads (far before the first query and
 * after the last one): a NaN there is refused, and names its sample. */
static void nan_anywhere_is_refused(void **state)
{
    (void)state;
    const size_t n = 100000, m = 100;
    double *x = malloc(n * sizeof *x), *tq = malloc(m * sizeof *tq), *y = malloc(m * sizeof *y);
    assert_non_null(x);
    assert_non_null(tq);
    assert_non_null(y);
    for (size_t i = 0; i < n; i++)
        x[i] = sin(1e-3 * (double)i);
    for (size_t i = 0; i < m; i++)
        tq[i] = 2.0 + 1e-3 * (double)i; /* a few ms in the middle of a 3.9 s record */
    gb_resampler *rs = gb_resampler_create(FS, n, tq, m, 0.3 * FS);
    assert_non_null(rs);
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_OK);
    const size_t where[3] = { 0, 12345, n - 1 };
    for (int k = 0; k < 3; k++) {
        double keep = x[where[k]];
        x[where[k]] = NAN;
        assert_int_equal(gb_resampler_execute(rs, x, y), GB_EDATA);
        char want[64];
        snprintf(want, sizeof want, "sample %zu ", where[k]);
        assert_non_null(strstr(gb_error_message(), want));
        x[where[k]] = keep;
    }
    gb_resampler_destroy(rs);
    free(x);
    free(tq);
    free(y);
}

static void bad_arguments_are_refused(void **state)
{
    (void)state;
    double x[100], tq[3] = { 0.0, 1e-3, 2e-3 }, y[3];
    for (int i = 0; i < 100; i++)
        x[i] = (double)i;
    assert_null(gb_resampler_create(0.0, 100, tq, 3, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create(NAN, 100, tq, 3, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create(FS, 3, tq, 3, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create(FS, 100, tq, 3, NAN));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create(FS, 100, NULL, 3, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create(FS, 100, tq, 0, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    /* t_query out of range: past the last sample, before the first, NaN */
    double late[2] = { 0.0, 100.0 / FS };
    assert_null(gb_resampler_create(FS, 100, late, 2, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "outside the record"));
    double early[2] = { -1e-6, 0.0 };
    assert_null(gb_resampler_create(FS, 100, early, 2, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    double nan_t[2] = { 0.0, NAN };
    assert_null(gb_resampler_create(FS, 100, nan_t, 2, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    double back[3] = { 1e-3, 0.5e-3, 2e-3 };
    assert_null(gb_resampler_create(FS, 100, back, 3, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "ascending"));
    /* the last sample itself is in range */
    double last[1] = { 99.0 / FS };
    gb_resampler *rs = gb_resampler_create(FS, 100, last, 1, 0.0);
    assert_non_null(rs);
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_OK);
    assert_close(y[0], 99.0, 0.5, 0); /* the reflected ramp bends at the end */
    gb_resampler_destroy(rs);

    rs = gb_resampler_create(FS, 100, tq, 3, 0.0);
    assert_non_null(rs);
    x[57] = NAN;
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "sample 57"));
    x[57] = INFINITY;
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_EDATA);
    /* a finite value beyond float range cannot go through the single-precision pass */
    x[57] = 1e39;
    assert_int_equal(gb_resampler_execute(rs, x, y), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "single-precision range"));
    x[57] = 57.0;
    assert_int_equal(gb_resampler_execute(rs, NULL, y), GB_EINVAL);
    assert_int_equal(gb_resampler_execute(NULL, x, y), GB_EINVAL);
    gb_resampler_destroy(rs);
}

/* Several channels resampled together give each channel's TSA exactly as alone (the
 * shared weights change no bit), with and without the anti-alias filter; a NaN in one
 * of them names it; bad arguments are refused. */
static void many_channels_equal_one_at_a_time(void **state)
{
    (void)state;
    const size_t n = 40000, S = 64, revs = 20, m = S * revs, nch = 3;
    double *x[3], *tsa_many[3], one[64], *tq = malloc(m * sizeof *tq);
    assert_non_null(tq);
    for (size_t c = 0; c < nch; c++) {
        x[c] = malloc(n * sizeof *x[c]);
        tsa_many[c] = malloc(S * sizeof *tsa_many[c]);
        assert_non_null(x[c]);
        assert_non_null(tsa_many[c]);
        for (size_t i = 0; i < n; i++)
            x[c][i] = sin(0.013 * (double)((c + 1) * i)) + 0.1 * (double)((i * (c + 3)) % 11);
    }
    /* one revolution per 1500 samples, from 0.1 s */
    for (size_t i = 0; i < m; i++)
        tq[i] = 0.1 + 1500.0 / FS * (double)i / (double)S;
    const double cutoffs[2] = { 0.0, 0.2 * FS };
    for (int k = 0; k < 2; k++) {
        gb_resampler *rs = gb_resampler_create(FS, n, tq, m, cutoffs[k]);
        assert_non_null(rs);
        const double *xc[3] = { x[0], x[1], x[2] };
        assert_int_equal(gb_resampler_execute_tsa_many(rs, xc, nch, S, tsa_many, NULL), GB_OK);
        for (size_t c = 0; c < nch; c++) {
            assert_int_equal(gb_resampler_execute_tsa(rs, x[c], S, one), GB_OK);
            assert_memory_equal(one, tsa_many[c], S * sizeof one[0]);
        }
        size_t failed = 99;
        x[1][777] = NAN;
        assert_int_equal(gb_resampler_execute_tsa_many(rs, xc, nch, S, tsa_many, &failed), GB_EDATA);
        assert_int_equal(failed, 1);
        assert_non_null(strstr(gb_error_message(), "sample 777"));
        x[1][777] = 0.0;
        assert_int_equal(gb_resampler_execute_tsa_many(rs, xc, 0, S, tsa_many, NULL), GB_EINVAL);
        assert_int_equal(gb_resampler_execute_tsa_many(rs, xc, nch, S + 2, tsa_many, NULL), GB_EINVAL);
        const double *holes[2] = { x[0], NULL };
        assert_int_equal(gb_resampler_execute_tsa_many(rs, holes, 2, S, tsa_many, NULL), GB_EINVAL);
        gb_resampler_destroy(rs);
    }
    for (size_t c = 0; c < nch; c++) {
        free(x[c]);
        free(tsa_many[c]);
    }
    free(tq);
}

/* A window source over x: each window is copied into a buffer of NaN, so a read
 * outside [a, b) would show; `fail_at` > 0 makes the window asked for beyond it fail. */
typedef struct copy_source {
    const double *x;
    double buf[70000];
    size_t fail_at, calls;
} copy_source;

static const double *copy_window(void *ctx, size_t a, size_t b)
{
    copy_source *cs = ctx;
    cs->calls++;
    if (cs->fail_at > 0 && b > cs->fail_at) {
        gb_error_set(GB_EIO, "window [%zu, %zu) cannot be read", a, b);
        return NULL;
    }
    assert_true(a < b && b - a <= 65536);
    for (size_t i = 0; i < sizeof cs->buf / sizeof cs->buf[0]; i++)
        cs->buf[i] = NAN;
    memcpy(cs->buf, cs->x + a, (b - a) * sizeof *cs->x);
    return cs->buf;
}

/* Channels read through window sources (as gb_chain_run_file reads a file) give the
 * bits of the same channels in memory, resampled (S = 0) and as TSAs, several at once;
 * a source that fails to read fails the run with its own error and no channel named. */
static void window_sources_equal_memory(void **state)
{
    (void)state;
    const size_t n = 40000, S = 64, revs = 20, m = S * revs, nch = 2;
    double *x[2], *tq = malloc(m * sizeof *tq), *want[2], *got[2];
    static copy_source cs[2];
    assert_non_null(tq);
    for (size_t c = 0; c < nch; c++) {
        x[c] = malloc(n * sizeof *x[c]);
        want[c] = malloc(m * sizeof *want[c]);
        got[c] = malloc(m * sizeof *got[c]);
        assert_true(x[c] != NULL && want[c] != NULL && got[c] != NULL);
        for (size_t i = 0; i < n; i++)
            x[c][i] = 3.0 + sin(0.021 * (double)((c + 2) * i)) + 0.05 * (double)((i * (c + 5)) % 7);
    }
    /* from the very first samples (the reflected first block) to near the end */
    for (size_t i = 0; i < m; i++)
        tq[i] = 0.002 + (((double)n - 40.0) / FS - 0.004) * (double)i / (double)(m - 1);
    const double cutoffs[2] = { 0.0, 0.2 * FS };
    for (int k = 0; k < 2; k++) {
        gb_resampler *rs = gb_resampler_create(FS, n, tq, m, cutoffs[k]);
        assert_non_null(rs);
        gb_sample_source src[2];
        for (size_t c = 0; c < nch; c++) {
            assert_int_equal(gb_resampler_execute(rs, x[c], want[c]), GB_OK);
            cs[c] = (copy_source){ .x = x[c] };
            src[c] = (gb_sample_source){ .length = n, .window = copy_window, .ctx = &cs[c] };
        }
        assert_int_equal(gb_resampler_run_sources(rs, src, nch, 0, got, NULL), GB_OK);
        for (size_t c = 0; c < nch; c++) {
            assert_true(cs[c].calls > n / 4096);
            assert_memory_equal(got[c], want[c], m * sizeof *got[c]);
        }
        double tsa[2][64], one[64], *tsa_p[2] = { tsa[0], tsa[1] };
        assert_int_equal(gb_resampler_run_sources(rs, src, nch, S, tsa_p, NULL), GB_OK);
        for (size_t c = 0; c < nch; c++) {
            assert_int_equal(gb_resampler_execute_tsa(rs, x[c], S, one), GB_OK);
            assert_memory_equal(one, tsa[c], sizeof one);
        }
        /* the second source cannot read past sample 20000 */
        cs[1].fail_at = 20000;
        size_t failed = 0;
        assert_int_equal(gb_resampler_run_sources(rs, src, nch, S, tsa_p, &failed), GB_EIO);
        assert_int_equal(failed, nch);
        assert_non_null(strstr(gb_error_message(), "cannot be read"));
        /* a source of another length than the plan is refused */
        src[1].length = n - 1;
        assert_int_equal(gb_resampler_run_sources(rs, src, nch, S, tsa_p, NULL), GB_EINVAL);
        gb_resampler_destroy(rs);
    }
    for (size_t c = 0; c < nch; c++) {
        free(x[c]);
        free(want[c]);
        free(got[c]);
    }
    free(tq);
}

/* Query times from a fill function, a window at a time (the chain's fine grid): the
 * same bits as the same times in an array, at any number of queries (windows of 4096:
 * 10000 queries take three, with overlaps where a block ends inside one); a failing
 * fill fails the run with its own error. */
typedef struct array_fill {
    const double *t;
    size_t calls, fail_from;
} array_fill;

static int fill_from_array(void *ctx, size_t first, size_t count, double *t)
{
    array_fill *af = ctx;
    af->calls++;
    if (first + count > af->fail_from)
        return gb_error_set(GB_EDATA, "fill: no times from query %zu", af->fail_from);
    memcpy(t, af->t + first, count * sizeof *t);
    return GB_OK;
}

static void filled_queries_equal_an_array(void **state)
{
    (void)state;
    const size_t n = 60000, S = 100, m = 100 * S;
    double *x = malloc(n * sizeof *x), *tq = malloc(m * sizeof *tq);
    double *want = malloc(m * sizeof *want), *got = malloc(m * sizeof *got);
    assert_true(x != NULL && tq != NULL && want != NULL && got != NULL);
    for (size_t i = 0; i < n; i++)
        x[i] = cos(0.013 * (double)i) + 0.3 * sin(0.0021 * (double)i * (double)i / (double)n);
    for (size_t i = 0; i < m; i++) {
        double u = (double)i / (double)m;
        tq[i] = 0.01 + 2.2 * (u + 0.05 * sin(6.0 * u));
    }
    const double cutoffs[2] = { 0.0, 0.3 * FS };
    for (int k = 0; k < 2; k++) {
        gb_resampler *a = gb_resampler_create(FS, n, tq, m, cutoffs[k]);
        array_fill af = { tq, 0, SIZE_MAX };
        gb_resampler *b = gb_resampler_create_filled(FS, n, m, tq[0], tq[m - 1], fill_from_array,
                                                     &af, cutoffs[k]);
        assert_non_null(a);
        assert_non_null(b);
        assert_int_equal(gb_resampler_execute(a, x, want), GB_OK);
        assert_int_equal(gb_resampler_execute(b, x, got), GB_OK);
        assert_memory_equal(got, want, m * sizeof *got);
        assert_true(af.calls >= 3);
        double ta[100], tb[100];
        assert_int_equal(gb_resampler_execute_tsa(a, x, S, ta), GB_OK);
        assert_int_equal(gb_resampler_execute_tsa(b, x, S, tb), GB_OK);   /* again from 0 */
        assert_memory_equal(ta, tb, sizeof ta);
        af.fail_from = 5000;
        assert_int_equal(gb_resampler_execute_tsa(b, x, S, tb), GB_EDATA);
        assert_non_null(strstr(gb_error_message(), "fill: no times from query 5000"));
        gb_resampler_destroy(a);
        gb_resampler_destroy(b);
    }
    /* bad plans */
    array_fill af = { tq, 0, SIZE_MAX };
    assert_null(gb_resampler_create_filled(FS, n, m, -1.0, tq[m - 1], fill_from_array, &af, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create_filled(FS, n, m, tq[0], 10.0, fill_from_array, &af, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_resampler_create_filled(FS, n, m, tq[0], tq[m - 1], NULL, &af, 0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    free(x);
    free(tq);
    free(want);
    free(got);
}

/* The single-precision pass works on the signal minus a per-block offset: adding a
 * large constant (a 200 N bearing force under a 1e-3 N ripple) moves the resampled
 * values by exactly that constant, to float rounding of the ripple (1e-6 of it here),
 * not of the 200 N (which would be 1.2e-5 N, 1e-2 of the ripple). With a slow drift
 * too, the blocks' offsets differ and the carried samples are moved between them. */
static void large_offset_keeps_small_ripple(void **state)
{
    (void)state;
    const size_t n = 60000, m = 40000;
    const double c = 200.0, a = 1e-3;
    double *r = malloc(n * sizeof *r), *x = malloc(n * sizeof *x), *tq = malloc(m * sizeof *tq);
    double *yr = malloc(m * sizeof *yr), *yx = malloc(m * sizeof *yx);
    assert_non_null(r);
    assert_non_null(x);
    assert_non_null(tq);
    assert_non_null(yr);
    assert_non_null(yx);
    for (int drift = 0; drift < 2; drift++) {
        for (size_t i = 0; i < n; i++) {
            double t = (double)i / FS;
            r[i] = a * cos(2.0 * M_PI * 130.0 * t) + (drift ? 2e-3 * t : 0.0);
            x[i] = c + r[i];
        }
        for (size_t i = 0; i < m; i++)
            tq[i] = 0.1 + 2.0 * (double)i / (double)m * (1.0 + 0.01 * sin(1e-3 * (double)i));
        for (int aa = 0; aa < 2; aa++) {
            gb_resampler *rs = gb_resampler_create(FS, n, tq, m, aa ? 0.3 * FS : 0.0);
            assert_non_null(rs);
            assert_int_equal(gb_resampler_execute(rs, r, yr), GB_OK);
            assert_int_equal(gb_resampler_execute(rs, x, yx), GB_OK);
            double worst = 0.0;
            for (size_t i = 0; i < m; i++)
                worst = fmax(worst, fabs((yx[i] - c) - yr[i]));
            print_message("offset %g + ripple %g (drift %d, anti-alias %d): max |y(c + r) - c - y(r)| = %.2e\n",
                          c, a, drift, aa, worst);
            assert_true(worst <= 1e-6 * a);
            gb_resampler_destroy(rs);
        }
    }
    free(r);
    free(x);
    free(tq);
    free(yr);
    free(yx);
}

/* ---- the streamed order-domain filter (gb_order_filter) ----------------------------- */
typedef struct capture {
    double **y;
    size_t nch, n, cap;
} capture;

static int capture_sink(void *ctx, const double *const *y, size_t n)
{
    capture *c = ctx;
    if (c->n + n > c->cap)
        return gb_error_set(GB_EINVAL, "capture: %zu + %zu outputs past %zu", c->n, n, c->cap);
    for (size_t i = 0; i < c->nch; i++)
        memcpy(c->y[i] + c->n, y[i], n * sizeof *y[i]);
    c->n += n;
    return GB_OK;
}

/* x[i] = sum_k A_k cos(k 2 pi i / M + phi_k) over the orders given, periodic in R M */
static double orders_at(double i, size_t M, const double *ord, const double *amp, size_t no)
{
    double v = 0.0;
    for (size_t k = 0; k < no; k++)
        v += amp[k] * cos(ord[k] * 2.0 * M_PI * i / (double)M + 0.3 * (double)k + 0.1);
    return v;
}

/* R revolutions of M points extended periodically by lead on each side, pushed in
 * chunks of `chunk` (0: all at once) through the filter; out[R S] (2 channels: x and
 * -2 x) */
static void filter_periodic(size_t M, size_t S, size_t R, const double *ord, const double *amp,
                            size_t no, size_t chunk, double *out0, double *out1)
{
    const size_t n_out = R * S, n_fine = R * M;
    double *y[2] = { out0, out1 };
    capture cap = { y, 2, 0, n_out };
    gb_order_filter *f = gb_order_filter_create(M, S, 2, n_out, capture_sink, &cap);
    if (f == NULL)
        fail_msg("order filter M = %zu, S = %zu: %s", M, S, gb_error_message());
    const size_t lead = gb_order_filter_lead(M, S);
    assert_int_equal(gb_order_filter_half_lengths(f, NULL, NULL), lead);
    const size_t total = n_fine + 2 * lead;
    double *x0 = malloc(total * sizeof *x0), *x1 = malloc(total * sizeof *x1);
    assert_non_null(x0);
    assert_non_null(x1);
    for (size_t i = 0; i < total; i++) {
        long long m = ((long long)i - (long long)lead) % (long long)n_fine;
        if (m < 0)
            m += (long long)n_fine;
        x0[i] = orders_at((double)m, M, ord, amp, no);
        x1[i] = -2.0 * x0[i];
    }
    if (chunk == 0)
        chunk = total;
    for (size_t a = 0; a < total; a += chunk) {
        size_t m = total - a < chunk ? total - a : chunk;
        const double *xs[2] = { x0 + a, x1 + a };
        assert_int_equal(gb_order_filter_push(f, xs, m), GB_OK);
    }
    assert_int_equal(gb_order_filter_finish(f), GB_OK);
    assert_int_equal(cap.n, n_out);
    gb_order_filter_destroy(f);
    free(x0);
    free(x1);
}

/* Orders below S/2 keep their amplitude and phase, orders above S/2 leave nothing
 * (each would fold onto S - k), at integer and non-integer M / S; the second channel
 * is -2 times the first. Truth: the same orders evaluated at the S-grid angles. */
static void order_filter_known_orders(void **state)
{
    (void)state;
    static const size_t cases[][3] = { { 1280, 1024, 30 }, { 720, 8, 40 }, { 1350, 64, 25 },
                                       { 6750, 256, 14 }, { 3000, 32, 20 } };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const size_t M = cases[c][0], S = cases[c][1], R = cases[c][2];
        const double h = (double)S / 2.0;
        /* passed: 1, 3, S/4 - 1, S/2 - 1; removed: S/2 + 1, S/2 + 3 (folds onto S/2 - 3),
         * 3 S / 4, 0.55 M (the fine grid's top) */
        const double ord[] = { 1, 3, h / 2 - 1, h - 1, h + 1, h + 3, 1.5 * h, floor(0.45 * (double)M) };
        const double amp[] = { 1.0, 0.7, 0.5, 0.4, 0.5, 0.5, 0.5, 0.3 };
        const size_t npass = 4, no = 8;
        const size_t n_out = R * S;
        double *y0 = malloc(n_out * sizeof *y0), *y1 = malloc(n_out * sizeof *y1);
        assert_non_null(y0);
        assert_non_null(y1);
        filter_periodic(M, S, R, ord, amp, no, 4093, y0, y1);
        double worst = 0.0, worst1 = 0.0;
        for (size_t j = 0; j < n_out; j++) {
            double truth = orders_at((double)j * (double)M / (double)S, M, ord, amp, npass);
            worst = fmax(worst, fabs(y0[j] - truth));
            worst1 = fmax(worst1, fabs(y1[j] + 2.0 * y0[j]));
        }
        size_t Kf = 0, Ki = 0;
        gb_order_filter *f = gb_order_filter_create(M, S, 1, 1, capture_sink, NULL);
        assert_non_null(f);
        gb_order_filter_half_lengths(f, &Kf, &Ki);
        gb_order_filter_destroy(f);
        print_message("order filter M = %4zu, S = %4zu (%zu rev, FIR half-length %zu = %.2f rev, "
                      "interpolator %zu taps): max |y - truth| %.2e, channel 2 %.1e\n", M, S, R, Kf,
                      (double)Kf / (double)M, 2 * Ki, worst, worst1);
        /* 160 dB: pass-band ripple and stop-band leak 1e-8 of each amplitude, summed
         * over the 8 orders (3.9 in all), plus the interpolator's as much */
        assert_true(worst <= 1e-7);
        assert_true(worst1 <= 1e-14);
        free(y0);
        free(y1);
    }
}

/* The output depends on the input, not on how it is pushed: pushes of 1, 777 and all
 * points give the same bits (the FFT blocks are fixed by position). */
static void order_filter_push_size_independent(void **state)
{
    (void)state;
    const size_t M = 1350, S = 64, R = 40, n_out = R * S;
    const double ord[] = { 1, 31, 33, 47 }, amp[] = { 1, 0.5, 0.5, 0.5 };
    double *a0 = malloc(n_out * sizeof *a0), *a1 = malloc(n_out * sizeof *a1);
    double *b0 = malloc(n_out * sizeof *b0), *b1 = malloc(n_out * sizeof *b1);
    assert_non_null(a0);
    assert_non_null(b1);
    filter_periodic(M, S, R, ord, amp, 4, 0, a0, a1);
    const size_t chunks[] = { 1, 777 };
    for (size_t c = 0; c < 2; c++) {
        filter_periodic(M, S, R, ord, amp, 4, chunks[c], b0, b1);
        assert_memory_equal(a0, b0, n_out * sizeof *a0);
        assert_memory_equal(a1, b1, n_out * sizeof *a1);
    }
    free(a0);
    free(a1);
    free(b0);
    free(b1);
}

static void order_filter_refuses_bad_input(void **state)
{
    (void)state;
    capture cap = { NULL, 1, 0, 0 };
    assert_null(gb_order_filter_create(1024, 1024, 1, 10, capture_sink, &cap));   /* M = S */
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_order_filter_create(1280, 1023, 1, 10, capture_sink, &cap));   /* S odd */
    assert_null(gb_order_filter_create(1280, 1024, 0, 10, capture_sink, &cap));   /* no channel */
    assert_null(gb_order_filter_create(1280, 1024, 1, 10, NULL, &cap));           /* no sink */
    assert_int_equal(gb_order_filter_lead(1024, 1024), 0);
    gb_order_filter_destroy(NULL);
    double *y[1] = { malloc(64 * sizeof(double)) };
    assert_non_null(y[0]);
    capture c2 = { y, 1, 0, 64 };
    gb_order_filter *f = gb_order_filter_create(720, 8, 1, 64, capture_sink, &c2);
    assert_non_null(f);
    double x[100];
    for (int i = 0; i < 100; i++)
        x[i] = sin(0.01 * i);
    const double *xs[1] = { x };
    assert_int_equal(gb_order_filter_push(f, xs, 100), GB_OK);
    /* too few points for 64 outputs */
    assert_int_equal(gb_order_filter_finish(f), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "needed"));
    x[7] = NAN;
    assert_int_equal(gb_order_filter_push(f, xs, 100), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "sample 107"));
    gb_order_filter_destroy(f);
    free(y[0]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(known_orders_under_fluctuating_speed),
        cmocka_unit_test(non_synchronous_components_average_out),
        cmocka_unit_test(pass_band_is_flat),
        cmocka_unit_test(no_order_above_half_s_aliases),
        cmocka_unit_test(ends_and_repeatability),
        cmocka_unit_test(many_channels_equal_one_at_a_time),
        cmocka_unit_test(window_sources_equal_memory),
        cmocka_unit_test(filled_queries_equal_an_array),
        cmocka_unit_test(large_offset_keeps_small_ripple),
        cmocka_unit_test(cutoff_and_margin),
        cmocka_unit_test(nan_anywhere_is_refused),
        cmocka_unit_test(bad_arguments_are_refused),
        cmocka_unit_test(order_filter_known_orders),
        cmocka_unit_test(order_filter_push_size_independent),
        cmocka_unit_test(order_filter_refuses_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
