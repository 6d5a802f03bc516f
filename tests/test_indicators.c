/* Gear condition indicators (src/dsp/indicators.c, docs/indicators.md) against closed
 * forms and hand-computed values, against an independent numpy implementation
 * (tests/support/indicators_numpy.py: inner products instead of FFTs, scipy's Hilbert
 * transform) on every indicator over a run of TSAs, and on their failure paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/indicators.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double theta(size_t j, size_t S)
{
    return 2.0 * M_PI * (double)j / (double)S;
}

static gb_indicators *make(size_t S, size_t Z)
{
    gb_indicator_options o;
    gb_indicator_options_init(&o, Z);
    gb_indicators *ind = gb_indicators_create(S, &o);
    if (ind == NULL)
        print_error("%s\n", gb_error_message());
    assert_non_null(ind);
    return ind;
}

/* FM4 of a mesh sinusoid plus a Gaussian residual: the difference signal is a linear
 * projection of Gaussian noise, so Gaussian; its normalised 4th, 6th and 8th moments
 * tend to 3, 15 and 105. S = 2^16: the sample kurtosis has sd sqrt(24/S) = 0.019, the
 * 6th moment about 0.6, the 8th about 8 (tolerances: 4 sd). */
static void test_fm4_sine_plus_gaussian(void **state)
{
    const size_t S = (size_t)1 << 16, Z = 37;
    double *x = malloc(S * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 7);
    for (size_t j = 0; j < S; j++)
        x[j] = 5.0 * cos((double)Z * theta(j, S) + 0.4) + 0.3 * gb_test_rng_normal(&rng);
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v;
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_close(v.fm4, 3.0, 0.08, 0.0);
    assert_close(v.m6a, 15.0, 2.5, 0.0);
    assert_close(v.m8a, 105.0, 35.0, 0.0);
    /* the difference holds the noise of every order but the mean, the mesh harmonics
     * and their sidebands: 0.3 sqrt(kept / (S/2)) */
    const double kept = (double)(S / 2 - 3 * (S / 2 / Z));
    assert_close(v.rms_difference, 0.3 * sqrt(kept / (double)(S / 2)), 0.003, 0.0);
    /* the TSA's kurtosis, A cos + N(0, s^2): (3 A^4/8 + 3 A^2 s^2 + 3 s^4) / (A^2/2 + s^2)^2 */
    const double A2 = 25.0, s2 = 0.09;
    assert_close(v.kurtosis, (3.0 * A2 * A2 / 8.0 + 3.0 * A2 * s2 + 3.0 * s2 * s2) / ((A2 / 2 + s2) * (A2 / 2 + s2)),
                 0.003, 0.0);
    gb_indicators_destroy(ind);
    free(x);
    (void)state;
}

/* NA4 of stationary noise: over a run of TSAs of one variance the denominator is the
 * current variance, and NA4 tends to the residual's kurtosis, 3 for Gaussian noise;
 * the first TSA of a run gives exactly the residual's own normalised kurtosis */
static void test_na4_stationary_noise(void **state)
{
    const size_t S = 8192, Z = 23, M = 30;
    double *x = malloc(S * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 12);
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v, first = { 0 };
    for (size_t m = 0; m < M; m++) {
        for (size_t j = 0; j < S; j++)
            x[j] = 2.0 * cos((double)Z * theta(j, S)) + 0.5 * gb_test_rng_normal(&rng);
        assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
        if (m == 0)
            first = v;
        /* sample kurtosis sd sqrt(24/S) = 0.054, the variance ratio's spread adds 2x */
        assert_close(v.na4, 3.0, 0.35, 0.0);
    }
    assert_int_equal(v.run_length, M);
    assert_int_equal(first.run_length, 1);
    /* one TSA: NA4 is the normalised kurtosis of its residual; with no sidebands
     * removed in the residual it differs from FM4 only by the sideband orders' noise */
    assert_close(first.na4, first.fm4, 0.1, 0.0);
    gb_indicators_reset(ind);
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_int_equal(v.run_length, 1);
    gb_indicators_destroy(ind);
    free(x);
    (void)state;
}

/* NA4 by hand: TSA_j = 3 cos(Z theta) + a_j cos(7 theta), Z = 20 (order 7 is neither a
 * mesh harmonic nor a first sideband), a = 1, 1, 1, 2: the residual's variance a^2/2,
 * its 4th moment 3 a^4 / 8; NA4 after the 4th = (3 * 16 / 8) / ((0.5 * 3 + 2) / 4)^2 =
 * 6 / 0.765625 = 7.836734693877551; after the 1st to 3rd: 1.5 (a sine's kurtosis) */
static void test_na4_by_hand(void **state)
{
    const size_t S = 256, Z = 20;
    const double a[4] = { 1.0, 1.0, 1.0, 2.0 };
    double x[256];
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v;
    for (int m = 0; m < 4; m++) {
        for (size_t j = 0; j < S; j++)
            x[j] = 3.0 * cos((double)Z * theta(j, S)) + a[m] * cos(7.0 * theta(j, S));
        assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
        if (m < 3)
            assert_close(v.na4, 1.5, 1e-12, 0.0);
    }
    assert_close(v.na4, 6.0 / 0.765625, 1e-12, 0.0);
    /* FM4 of the difference (the same sine): 1.5; energy ratio rms(2 cos)/rms(3 cos) */
    assert_close(v.fm4, 1.5, 1e-12, 0.0);
    assert_close(v.energy_ratio, 2.0 / 3.0, 1e-13, 0.0);
    gb_indicators_destroy(ind);
    (void)state;
}

/* kurtosis of a sine: mean cos^4 / (mean cos^2)^2 = (3/8) / (1/4) = 1.5; its rms
 * A / sqrt 2, crest factor sqrt 2, peak to peak 2 A */
static void test_kurtosis_of_sine(void **state)
{
    const size_t S = 1024, Z = 12;
    double x[1024];
    for (size_t j = 0; j < S; j++)
        x[j] = 2.5 * cos(5.0 * theta(j, S) + 0.3);
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v;
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_close(v.kurtosis, 1.5, 1e-12, 0.0);
    assert_close(v.rms, 2.5 / sqrt(2.0), 1e-13, 0.0);
    /* no mesh content: FM0, the energy ratio and the SER are not defined */
    assert_true(isnan(v.fm0));
    assert_true(isnan(v.energy_ratio));
    assert_true(isnan(v.ser));
    gb_indicators_destroy(ind);
    (void)state;
}

/* FM0 of pure mesh harmonics: cos(Z theta) alone gives 2 A / A = 2; cos(u) + 0.5
 * cos(2u) spans 1.5 (u = 0) to -0.75 (cos u = -1/2, on the grid: S = 960, Z = 20, u =
 * 2 pi n / 48 reaches 2 pi / 3), so FM0 = 2.25 / 1.5 = 1.5. The residual and the
 * difference hold only rounding: FM4, NA4, M6A, M8A are not defined (NAN). */
static void test_fm0_pure_mesh(void **state)
{
    const size_t S = 960, Z = 20;
    double x[960], reg[960], res[960];
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v;
    for (size_t j = 0; j < S; j++)
        x[j] = 4.0 * cos((double)Z * theta(j, S) - 2.0 * M_PI * 5.0 / 48.0);
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_close(v.fm0, 2.0, 1e-12, 0.0);
    for (size_t j = 0; j < S; j++)
        x[j] = cos((double)Z * theta(j, S)) + 0.5 * cos(2.0 * (double)Z * theta(j, S));
    gb_indicator_signals sig = { .regular = reg, .residual = res };
    assert_int_equal(gb_indicators_execute(ind, x, &v, &sig), GB_OK);
    assert_close(v.fm0, 1.5, 1e-12, 0.0);
    assert_int_equal(v.mesh_harmonics, 24);
    assert_true(isnan(v.fm4) && isnan(v.m6a) && isnan(v.m8a) && isnan(v.na4));
    assert_true(isnan(v.energy_ratio) == 0 && v.energy_ratio < 1e-12);
    for (size_t j = 0; j < S; j++) {
        assert_close(reg[j], x[j], 1e-13, 0.0);
        assert_close(res[j], 0.0, 1e-13, 0.0);
    }
    gb_indicators_destroy(ind);
    (void)state;
}

/* SER and the sideband level factor of known sidebands: A_Z = 1.0 and pairs Z +- i of
 * 0.1, 0.05, 0.02 (i = 1..3): SER = 2 (0.17) / 1 = 0.34; SLF = (0.1 + 0.1) / sd, sd =
 * sqrt((1 + 2 (0.01 + 0.0025 + 0.0004)) / 2) */
static void test_ser_known_sidebands(void **state)
{
    const size_t S = 512, Z = 31;
    const double sb[3] = { 0.1, 0.05, 0.02 };
    double x[512];
    for (size_t j = 0; j < S; j++) {
        const double th = theta(j, S);
        x[j] = cos((double)Z * th + 0.2);
        for (int i = 1; i <= 3; i++)
            x[j] += sb[i - 1] * (cos((double)(Z - i) * th + 0.1 * i) + cos((double)(Z + i) * th - 0.7 * i));
    }
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v;
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_int_equal(v.ser_sidebands, 6);
    assert_close(v.ser, 0.34, 1e-13, 0.0);
    assert_close(v.sideband_level_factor, 0.2 / sqrt((1.0 + 2.0 * (0.01 + 0.0025 + 0.0004)) / 2.0), 1e-13, 0.0);
    /* the difference removes Z +- 1 only: what is left is the pairs i = 2, 3 */
    assert_close(v.rms_difference, sqrt(0.05 * 0.05 + 0.02 * 0.02), 1e-13, 0.0);
    gb_indicators_destroy(ind);
    /* SER's pairs are capped at Z - 1 */
    gb_indicator_options o;
    gb_indicator_options_init(&o, 4);
    ind = gb_indicators_create(S, &o);
    assert_non_null(ind);
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_int_equal(v.ser_sidebands, 3);
    gb_indicators_destroy(ind);
    (void)state;
}

/* NB4: the mesh tone amplitude-modulated by (1 + m cos(theta)) has the envelope
 * A (1 + m cos theta) in the mesh band: its normalised 4th moment over its own variance
 * is that of a cosine, 1.5 */
static void test_nb4_envelope(void **state)
{
    const size_t S = 1024, Z = 25;
    double x[1024], env[1024];
    for (size_t j = 0; j < S; j++)
        x[j] = 2.0 * (1.0 + 0.3 * cos(theta(j, S))) * cos((double)Z * theta(j, S));
    gb_indicators *ind = make(S, Z);
    gb_indicator_values v;
    gb_indicator_signals sig = { .envelope = env };
    assert_int_equal(gb_indicators_execute(ind, x, &v, &sig), GB_OK);
    assert_int_equal(v.nb4_halfwidth, 12);
    for (size_t j = 0; j < S; j++)
        assert_close(env[j], 2.0 * (1.0 + 0.3 * cos(theta(j, S))), 1e-12, 0.0);
    assert_close(v.nb4, 1.5, 1e-10, 0.0);
    gb_indicators_destroy(ind);
    (void)state;
}

/* every indicator of a run against the numpy twin, for two option sets */
static void compare_numpy(size_t S, size_t Z, int regsb, size_t ser_n, size_t h)
{
    enum { M = 6 };
    double *x = malloc(M * S * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 99 + Z);
    for (size_t m = 0; m < M; m++) {
        for (size_t j = 0; j < S; j++) {
            const double th = theta(j, S);
            double v = 0.7 + 3.0 * cos((double)Z * th + 0.1) + 1.2 * cos(2.0 * (double)Z * th - 0.5) +
                       0.4 * cos((double)(Z - 1) * th) + 0.3 * cos((double)(Z + 2) * th + 1.0) +
                       0.5 * cos(th + 0.2 * (double)m) + 0.2 * gb_test_rng_normal(&rng);
            /* a tooth fault growing over the run: an impulse once per revolution */
            const double d = (double)j - 0.3 * (double)S;
            v += 0.4 * (double)m * exp(-d * d / 8.0);
            x[m * S + j] = v;
        }
    }
    char *tmp = gb_test_tmpdir();
    assert_non_null(tmp);
    char in[4096], out[4096], cmd[10000];
    snprintf(in, sizeof in, "%s", gb_test_path(tmp, "tsas.f64"));
    snprintf(out, sizeof out, "%s", gb_test_path(tmp, "numpy.txt"));
    FILE *f = fopen(in, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(x, sizeof *x, M * S, f), M * S);
    assert_int_equal(fclose(f), 0);
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/tests/support/indicators_numpy.py %s %zu %zu %d %zu %zu %s",
             gb_test_source_dir(), in, S, Z, regsb, ser_n, h, out);
    assert_int_equal(system(cmd), 0);
    gb_indicator_options o;
    gb_indicator_options_init(&o, Z);
    o.regular_sidebands = regsb;
    o.ser_sidebands = ser_n;
    o.nb4_halfwidth = h;
    gb_indicators *ind = gb_indicators_create(S, &o);
    assert_non_null(ind);
    f = fopen(out, "r");
    assert_non_null(f);
    for (size_t m = 0; m < M; m++) {
        gb_indicator_values v;
        assert_int_equal(gb_indicators_execute(ind, x + m * S, &v, NULL), GB_OK);
        const double c[15] = { v.fm0, v.fm4, v.m6a, v.m8a, v.na4, v.nb4, v.energy_ratio,
                               v.sideband_level_factor, v.ser, v.kurtosis, v.rms, v.crest_factor,
                               v.peak_to_peak, v.rms_residual, v.rms_difference };
        static const char *const names[15] = { "fm0", "fm4", "m6a", "m8a", "na4", "nb4", "energy_ratio",
                                               "sideband_level_factor", "ser", "kurtosis", "rms",
                                               "crest_factor", "peak_to_peak", "rms_residual",
                                               "rms_difference" };
        for (int q = 0; q < 15; q++) {
            double p;
            assert_int_equal(fscanf(f, "%lf", &p), 1);
            if (!(fabs(c[q] - p) <= 1e-9 * fabs(p) + 1e-12))
                fail_msg("TSA %zu, %s: C %.17g, numpy %.17g", m, names[q], c[q], p);
        }
    }
    fclose(f);
    gb_indicators_destroy(ind);
    gb_test_rmtree(tmp);
    free(tmp);
    free(x);
}

static void test_against_numpy(void **state)
{
    compare_numpy(512, 17, 0, 6, 0);
    compare_numpy(1024, 40, 1, 4, 5);
    (void)state;
}

static void test_failures(void **state)
{
    gb_indicator_options o;
    gb_indicator_options_init(&o, 2);
    assert_null(gb_indicators_create(256, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "mesh order 2"));
    gb_indicator_options_init(&o, 1);
    assert_null(gb_indicators_create(256, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_indicator_options_init(&o, 128);
    assert_null(gb_indicators_create(256, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "raise the samples per revolution"));
    gb_indicator_options_init(&o, 10);
    assert_null(gb_indicators_create(255, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_indicators_create(6, &o));
    assert_null(gb_indicators_create(256, NULL));
    gb_indicators *ind = gb_indicators_create(256, &o);
    assert_non_null(ind);
    double x[256] = { 0 };
    gb_indicator_values v;
    /* a zero TSA: defined rms 0, everything else not defined */
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_OK);
    assert_true(v.rms == 0.0 && isnan(v.fm4) && isnan(v.kurtosis) && isnan(v.fm0) && isnan(v.na4));
    x[17] = NAN;
    assert_int_equal(gb_indicators_execute(ind, x, &v, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "sample 17"));
    assert_int_equal(gb_indicators_execute(ind, NULL, &v, NULL), GB_EINVAL);
    assert_int_equal(gb_indicators_execute(NULL, x, &v, NULL), GB_EINVAL);
    gb_indicators_destroy(ind);
    gb_indicators_destroy(NULL);
    gb_indicators_reset(NULL);
    gb_indicator_options_init(NULL, 3);
    (void)state;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fm4_sine_plus_gaussian),
        cmocka_unit_test(test_na4_stationary_noise),
        cmocka_unit_test(test_na4_by_hand),
        cmocka_unit_test(test_kurtosis_of_sine),
        cmocka_unit_test(test_fm0_pure_mesh),
        cmocka_unit_test(test_ser_known_sidebands),
        cmocka_unit_test(test_nb4_envelope),
        cmocka_unit_test(test_against_numpy),
        cmocka_unit_test(test_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
