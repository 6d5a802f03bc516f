/* Normalisation, check 1 (shape) and check 2 (trend) against known answers (docs/validate.md): a TSA against a circularly shifted, scaled and offset copy of itself
 * aligns exactly; added noise lowers the correlation as the signal-to-noise ratio
 * says; trend series computed by hand. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/dsp.h"
#include "gearbench/error.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void normalize_divides_by_the_largest_magnitude(void **state)
{
    (void)state;
    double x[4] = { 1.0, -4.0, 2.0, 3.0 }, out[4];
    assert_int_equal(gb_normalize_max(x, 4, out), GB_OK);
    assert_close(out[0], 0.25, 0, 0);
    assert_close(out[1], -1.0, 0, 0);
    assert_close(out[3], 0.75, 0, 0);
    /* in place */
    double y[3] = { 2.0, 8.0, 4.0 };
    assert_int_equal(gb_normalize_max(y, 3, y), GB_OK);
    assert_close(y[0], 0.25, 0, 0);
    assert_close(y[1], 1.0, 0, 0);
    assert_close(y[2], 0.5, 0, 0);
    double z[2] = { 0.0, 0.0 };
    assert_int_equal(gb_normalize_max(z, 2, out), GB_EDATA);
    z[1] = NAN;
    assert_int_equal(gb_normalize_max(z, 2, out), GB_EDATA);
    z[1] = INFINITY;
    assert_int_equal(gb_normalize_max(z, 2, out), GB_EDATA);
    assert_int_equal(gb_normalize_max(x, 0, out), GB_EINVAL);
    assert_int_equal(gb_normalize_max(NULL, 2, out), GB_EINVAL);
}

static void tsa_shape(double *x, size_t n)
{
    for (size_t j = 0; j < n; j++) {
        double th = 2.0 * M_PI * (double)j / (double)n;
        x[j] = cos(th) + 0.4 * sin(2.0 * th + 0.3) + 0.15 * cos(7.0 * th - 1.0);
    }
}

static void shifted_scaled_copy_aligns_exactly(void **state)
{
    (void)state;
    const size_t n = 1024;
    double e[1024], u[1024], al[1024], en[1024];
    tsa_shape(e, n);
    const size_t shifts[] = { 0, 1, 100, 512, 700, 1023 };
    for (size_t c = 0; c < sizeof shifts / sizeof shifts[0]; c++) {
        size_t d = shifts[c];
        /* num = 3.5 * exp delayed by -d (i.e. leading by d), plus an offset */
        for (size_t j = 0; j < n; j++)
            u[j] = 3.5 * e[(j + d) % n] + 12.0;
        gb_shape_metrics m;
        assert_int_equal(gb_shape_compare(e, u, n, &m, al), GB_OK);
        assert_int_equal(m.shift_samples, d);
        double deg = 360.0 * (double)d / (double)n;
        if (deg > 180.0)
            deg -= 360.0;
        assert_close(m.shift_deg, deg, 1e-12, 0);
        assert_close(m.correlation, 1.0, 1e-12, 0);
        assert_close(m.nrmse, 0.0, 1e-12, 0);
        /* the aligned copy is exp normalised: zero mean, unit peak */
        double mean = 0.0, peak = 0.0;
        for (size_t j = 0; j < n; j++)
            mean += e[j];
        mean /= (double)n;
        for (size_t j = 0; j < n; j++)
            peak = fmax(peak, fabs(e[j] - mean));
        for (size_t j = 0; j < n; j++) {
            en[j] = (e[j] - mean) / peak;
            assert_close(al[j], en[j], 1e-12, 0);
        }
    }
    /* aligned may be NULL */
    gb_shape_metrics m;
    assert_int_equal(gb_shape_compare(e, e, n, &m, NULL), GB_OK);
    assert_int_equal(m.shift_samples, 0);
    assert_close(m.shift_deg, 0.0, 0, 0);
}

/* A shape periodic within the revolution (order 2 only) has two equal maxima: the
 * smaller shift is reported, whichever way round. */
static void ties_take_the_smallest_shift(void **state)
{
    (void)state;
    const size_t n = 360;
    double e[360], u[360];
    for (size_t j = 0; j < n; j++) {
        e[j] = cos(2.0 * 2.0 * M_PI * (double)j / (double)n);
        u[j] = cos(2.0 * 2.0 * M_PI * ((double)j + 10.0) / (double)n);
    }
    gb_shape_metrics m;
    assert_int_equal(gb_shape_compare(e, u, n, &m, NULL), GB_OK);
    assert_int_equal(m.shift_samples, 10);
    assert_close(m.shift_deg, 10.0, 1e-12, 0);
    assert_close(m.correlation, 1.0, 1e-12, 0);
}

/* exp clean, num = shifted exp + white noise of rms sigma (relative to the signal's
 * rms s): the expected Pearson coefficient is s / sqrt(s^2 + sigma^2); the nrmse
 * grows with sigma. */
static void noise_degrades_as_expected(void **state)
{
    (void)state;
    const size_t n = 4096;
    double *e = malloc(n * sizeof *e), *u = malloc(n * sizeof *u);
    assert_non_null(e);
    assert_non_null(u);
    tsa_shape(e, n);
    double s2 = 0.0, mean = 0.0;
    for (size_t j = 0; j < n; j++)
        mean += e[j] / (double)n;
    for (size_t j = 0; j < n; j++)
        s2 += (e[j] - mean) * (e[j] - mean) / (double)n;
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 77);
    double last_nrmse = 0.0;
    const double sig[] = { 0.05, 0.2, 0.5 };
    for (int c = 0; c < 3; c++) {
        for (size_t j = 0; j < n; j++)
            u[j] = e[(j + 300) % n] + sig[c] * gb_test_rng_normal(&rng);
        gb_shape_metrics m;
        assert_int_equal(gb_shape_compare(e, u, n, &m, NULL), GB_OK);
        double want = sqrt(s2) / sqrt(s2 + sig[c] * sig[c]);
        /* sd of a sample correlation ~ (1 - rho^2) / sqrt(n): 4 sd */
        assert_close(m.correlation, want, 4.0 * (1.0 - want * want) / sqrt((double)n) + 1e-6, 0);
        /* the correlation peak of a smooth shape is broad: noise moves its maximum
         * by a few samples of 4096 (0.5 degree allowed) */
        assert_true(labs((long)m.shift_samples - 300) <= 6);
        assert_true(m.nrmse > last_nrmse);
        last_nrmse = m.nrmse;
    }
    free(e);
    free(u);
}

static void shape_compare_refuses_bad_input(void **state)
{
    (void)state;
    double e[8] = { 1, 2, 3, 4, 5, 6, 7, 8 }, c[8] = { 2, 2, 2, 2, 2, 2, 2, 2 };
    gb_shape_metrics m;
    assert_int_equal(gb_shape_compare(e, c, 8, &m, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "numerical"));
    assert_int_equal(gb_shape_compare(c, e, 8, &m, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "experimental"));
    e[3] = NAN;
    assert_int_equal(gb_shape_compare(e, e, 8, &m, NULL), GB_EDATA);
    e[3] = 4.0;
    assert_int_equal(gb_shape_compare(e, e, 1, &m, NULL), GB_EINVAL);
    assert_int_equal(gb_shape_compare(e, NULL, 8, &m, NULL), GB_EINVAL);
    assert_int_equal(gb_shape_compare(e, e, 8, NULL, NULL), GB_EINVAL);
    /* odd lengths work too */
    assert_int_equal(gb_shape_compare(e, e, 7, &m, NULL), GB_OK);
    assert_close(m.correlation, 1.0, 1e-12, 0);
}

/* exp 1, 2, 3 -> 1/3, 2/3, 1; num 2, 4, 5 -> 0.4, 0.8, 1: both rise, agreement 1,
 * largest difference |2/3 - 0.8| = 2/15. */
static void trend_of_known_series(void **state)
{
    (void)state;
    gb_trend_metrics m;
    double e1[] = { 1, 2, 3 }, n1[] = { 2, 4, 5 };
    assert_int_equal(gb_trend_compare(e1, n1, 3, &m), GB_OK);
    assert_close(m.agreement, 1.0, 0, 0);
    assert_close(m.max_difference, 2.0 / 15.0, 1e-15, 0);
    assert_int_equal(m.exp_rising, 1);
    assert_int_equal(m.num_rising, 1);
    /* exp 3, 2, 4 (down, up) against num 1, 2, 3 (up, up): half agree; normalised
     * 0.75, 0.5, 1 vs 1/3, 2/3, 1: largest difference 0.75 - 1/3 */
    double e2[] = { 3, 2, 4 }, n2[] = { 1, 2, 3 };
    assert_int_equal(gb_trend_compare(e2, n2, 3, &m), GB_OK);
    assert_close(m.agreement, 0.5, 0, 0);
    assert_close(m.max_difference, 0.75 - 1.0 / 3.0, 1e-15, 0);
    assert_int_equal(m.exp_rising, 0);
    assert_int_equal(m.num_rising, 1);
    /* flat steps count as their own sign: 1, 1, 2 vs 2, 2, 4 agree fully, neither
     * rises strictly */
    double e3[] = { 1, 1, 2 }, n3[] = { 2, 2, 4 };
    assert_int_equal(gb_trend_compare(e3, n3, 3, &m), GB_OK);
    assert_close(m.agreement, 1.0, 0, 0);
    assert_close(m.max_difference, 0.0, 0, 0);
    assert_int_equal(m.exp_rising, 0);
    /* one value: no change to agree on */
    assert_int_equal(gb_trend_compare(e1, n1, 1, &m), GB_OK);
    assert_true(isnan(m.agreement));
    assert_close(m.max_difference, 0.0, 0, 0);
}

static void trend_refuses_bad_input(void **state)
{
    (void)state;
    gb_trend_metrics m;
    double z[] = { 0, 0 }, v[] = { 1, 2 }, nanv[] = { 1, NAN };
    assert_int_equal(gb_trend_compare(z, v, 2, &m), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "experimental"));
    assert_int_equal(gb_trend_compare(v, nanv, 2, &m), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "numerical"));
    assert_int_equal(gb_trend_compare(v, v, 0, &m), GB_EINVAL);
    assert_int_equal(gb_trend_compare(v, v, 2, NULL), GB_EINVAL);
}

/* A shift of a fraction of a sample: a band-limited shape (orders 1 and 200 of 1024
 * samples) and the same shape leading by d + 0.5 samples. Aligned on whole samples the
 * order-200 line would stay 2 pi 200 0.5 / 1024 = 0.61 rad out of phase (correlation
 * (1 + 0.25 cos 0.61) / 1.25 = 0.966); the continuous shift aligns it exactly. */
static void fractional_shift_aligns_exactly(void **state)
{
    (void)state;
    const size_t n = 1024;
    double e[1024], u[1024], al[1024];
    const double fr[] = { 0.5, 0.37, 0.9 };
    const double whole[] = { 0.0, 10.0, 1000.0 };
    for (size_t c = 0; c < 3; c++) {
        const double d = whole[c] + fr[c];
        for (size_t j = 0; j < n; j++) {
            double th = 2.0 * M_PI * (double)j / (double)n, dt = 2.0 * M_PI * d / (double)n;
            e[j] = cos(th) + 0.5 * cos(200.0 * th + 0.2);
            u[j] = 2.0 * (cos(th + dt) + 0.5 * cos(200.0 * (th + dt) + 0.2)) - 3.0;
        }
        gb_shape_metrics m;
        assert_int_equal(gb_shape_compare(e, u, n, &m, al), GB_OK);
        assert_close(m.correlation, 1.0, 1e-12, 0);
        double deg = 360.0 * d / (double)n;
        if (deg > 180.0)
            deg -= 360.0;
        assert_close(m.shift_deg, deg, 1e-9, 0);
        assert_int_equal(m.shift_samples, (size_t)llround(d) % n);
        /* the aligned copy is exp up to one factor: each is scaled to its own largest
         * sample, and where the samples fall on the order-200 line differs between the
         * two (so the nrmse is small, not 0: below 1e-3 here) */
        double see = 0.0, sae = 0.0;
        for (size_t j = 0; j < n; j++) {
            see += e[j] * e[j];
            sae += al[j] * e[j];
        }
        const double g = sae / see;
        for (size_t j = 0; j < n; j++)
            assert_close(al[j], g * e[j], 1e-10, 0);
        assert_true(m.nrmse < 1e-3);
    }
}

static void shift_refine_finds_a_known_shift(void **state)
{
    (void)state;
    const size_t S = 512, K = 40;
    double cross[80];
    const double tau = 37.28;
    for (size_t k = 1; k <= K; k++) {
        double a = 1.0 / (double)k, w = 2.0 * M_PI * (double)k / (double)S;
        cross[2 * (k - 1)] = a * a * cos(-w * tau);
        cross[2 * (k - 1) + 1] = a * a * sin(-w * tau);
    }
    /* C(t) = sum_k a_k^2 cos(w_k (t - tau)): its maximum is at t = tau */
    assert_close(gb_shift_refine(cross, K, S, 37.0), tau, 1e-9, 0);
    assert_close(gb_shift_refine(cross, K, S, 38.0), tau, 1e-9, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(normalize_divides_by_the_largest_magnitude),
        cmocka_unit_test(shifted_scaled_copy_aligns_exactly),
        cmocka_unit_test(ties_take_the_smallest_shift),
        cmocka_unit_test(fractional_shift_aligns_exactly),
        cmocka_unit_test(shift_refine_finds_a_known_shift),
        cmocka_unit_test(noise_degrades_as_expected),
        cmocka_unit_test(shape_compare_refuses_bad_input),
        cmocka_unit_test(trend_of_known_series),
        cmocka_unit_test(trend_refuses_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
