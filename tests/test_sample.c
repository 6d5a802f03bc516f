/* The sampler and the Sobol' estimators (src/validate/sample.c, docs/uncertainty.md)
 * against known answers: the Ishigami function's closed-form first-order and total
 * indices (a = 7, b = 0.1, X_i ~ U(-pi, pi)) within 0.02 on the library's own Saltelli
 * design; Latin hypercube stratification (each of the n strata of each dimension holds
 * exactly one point); reproducibility (the same seed gives the same points bit for bit,
 * another seed others); the normal quantile against scipy.stats.norm.ppf to 1e-9
 * relative (a table scipy 1.10.1 printed, below); uniform and normal distributions
 * through their quantiles; percentile bands against hand-computed order statistics;
 * the refusals of malformed distributions. No model. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/sample.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the Ishigami function ------------------------------------------------------------ */

static double ishigami(const double *x)
{
    const double a = 7.0, b = 0.1;
    double s1 = sin(x[0]), s2 = sin(x[1]);
    return s1 + a * s2 * s2 + b * pow(x[2], 4) * s1;
}

/* The closed forms (Ishigami and Homma 1990; Saltelli et al. 2008, sec. 4.9):
 * V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2, V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8,
 * V3 = 0, V13 = b^2 pi^8 (1/18 - 1/50). */
static void ishigami_exact(double S[3], double ST[3])
{
    const double a = 7.0, b = 0.1, pi4 = pow(M_PI, 4), pi8 = pow(M_PI, 8);
    double V = a * a / 8 + b * pi4 / 5 + b * b * pi8 / 18 + 0.5;
    double V1 = 0.5 * pow(1 + b * pi4 / 5, 2), V2 = a * a / 8, V13 = b * b * pi8 * (1.0 / 18 - 1.0 / 50);
    S[0] = V1 / V;
    S[1] = V2 / V;
    S[2] = 0.0;
    ST[0] = (V1 + V13) / V;
    ST[1] = V2 / V;
    ST[2] = V13 / V;
}

/* max |estimate - exact| over S and ST for n base samples and one seed */
static double ishigami_error(size_t n, uint64_t seed, double S[3], double ST[3], double lo[3],
                             double hi[3])
{
    const size_t d = 3, rows = gb_saltelli_rows(n, d);
    double *u = malloc(rows * d * sizeof *u), *y = malloc(rows * sizeof *y);
    assert_non_null(u);
    assert_non_null(y);
    assert_int_equal(gb_saltelli_design(n, d, seed, u), GB_OK);
    gb_dist x = {GB_DIST_UNIFORM, -M_PI, M_PI};
    for (size_t k = 0; k < rows; k++) {
        double p[3];
        for (size_t j = 0; j < d; j++)
            p[j] = gb_dist_quantile(&x, u[k * d + j]);
        y[k] = ishigami(p);
    }
    double slo[3], shi[3], tlo[3], thi[3];
    gb_sobol_result info;
    assert_int_equal(gb_sobol_indices(y, n, d, S, ST, lo != NULL ? 200 : 0, seed, slo, shi, tlo,
                                      thi, &info), GB_OK);
    assert_int_equal(info.used, n);
    if (lo != NULL)
        for (size_t j = 0; j < d; j++) {
            lo[j] = slo[j];
            hi[j] = shi[j];
        }
    double eS[3], eT[3], err = 0.0;
    ishigami_exact(eS, eT);
    for (size_t j = 0; j < d; j++)
        err = fmax(err, fmax(fabs(S[j] - eS[j]), fabs(ST[j] - eT[j])));
    free(u);
    free(y);
    return err;
}

static void test_ishigami_closed_form(void **state)
{
    (void)state;
    double eS[3], eT[3];
    ishigami_exact(eS, eT);
    /* the closed forms themselves, as the literature prints them */
    assert_close(eS[0], 0.3139, 1e-4, 0);
    assert_close(eS[1], 0.4424, 1e-4, 0);
    assert_close(eT[0], 0.5576, 1e-4, 0);
    assert_close(eT[2], 0.2437, 1e-4, 0);
    /* N = 131072 base samples (131072 x 5 = 655360 evaluations), seed 1 */
    double S[3], ST[3], lo[3], hi[3];
    double err = ishigami_error(131072, 1, S, ST, lo, hi);
    print_message("Ishigami N=131072 seed 1: S = %.4f %.4f %.4f (exact %.4f %.4f 0), ST = %.4f "
                  "%.4f %.4f (exact %.4f %.4f %.4f); max error %.4f\n", S[0], S[1], S[2], eS[0],
                  eS[1], ST[0], ST[1], ST[2], eT[0], eT[1], eT[2], err);
    assert_true(err < 0.02);
    /* the bootstrap intervals hold their estimate and are not absurdly wide */
    for (int j = 0; j < 3; j++) {
        assert_true(lo[j] <= S[j] + 1e-12 && S[j] <= hi[j] + 1e-12);
        assert_true(hi[j] - lo[j] < 0.1);
    }
    /* the estimator, not one lucky seed: 10 seeds, all within 0.02 */
    double worst = 0.0;
    for (uint64_t seed = 2; seed < 12; seed++)
        worst = fmax(worst, ishigami_error(131072, seed, S, ST, NULL, NULL));
    print_message("Ishigami N=131072 seeds 2..11: worst error %.4f\n", worst);
    assert_true(worst < 0.02);
}

/* A function of x0 alone: S_0 = S_T0 = 1 and the others exactly 0 (AB_i = A in f). */
static void test_sobol_inert_inputs(void **state)
{
    (void)state;
    const size_t n = 1024, d = 3, rows = gb_saltelli_rows(n, d);
    assert_int_equal(rows, 1024 * 5);
    double *u = malloc(rows * d * sizeof *u), *y = malloc(rows * sizeof *y);
    assert_int_equal(gb_saltelli_design(n, d, 7, u), GB_OK);
    for (size_t k = 0; k < rows; k++)
        y[k] = u[k * d] * u[k * d];
    double S[3], ST[3];
    assert_int_equal(gb_sobol_indices(y, n, d, S, ST, 0, 0, NULL, NULL, NULL, NULL, NULL), GB_OK);
    assert_true(S[1] == 0.0 && ST[1] == 0.0 && S[2] == 0.0 && ST[2] == 0.0);
    assert_close(ST[0], 1.0, 0.05, 0);
    assert_close(S[0], 1.0, 0.05, 0);
    /* a non-finite output drops its base sample, the rest stands */
    y[3] = NAN;
    gb_sobol_result info;
    assert_int_equal(gb_sobol_indices(y, n, d, S, ST, 0, 0, NULL, NULL, NULL, NULL, &info), GB_OK);
    assert_int_equal(info.used, n - 1);
    assert_true(S[2] == 0.0);
    /* constant output: V = 0, no index */
    for (size_t k = 0; k < rows; k++)
        y[k] = 3.0;
    assert_int_equal(gb_sobol_indices(y, n, d, S, ST, 0, 0, NULL, NULL, NULL, NULL, NULL), GB_OK);
    assert_true(isnan(S[0]) && isnan(ST[0]));
    assert_int_equal(gb_sobol_indices(NULL, n, d, S, ST, 0, 0, NULL, NULL, NULL, NULL, NULL), GB_EINVAL);
    free(u);
    free(y);
}

/* ---- Latin hypercube ------------------------------------------------------------------ */

static void test_lhs_strata(void **state)
{
    (void)state;
    static const size_t ns[] = {1, 2, 7, 100, 1000};
    for (size_t t = 0; t < sizeof ns / sizeof ns[0]; t++) {
        size_t n = ns[t], d = 5;
        double *u = malloc(n * d * sizeof *u);
        unsigned char *hit = calloc(n, 1);
        assert_int_equal(gb_lhs(n, d, 42 + t, u), GB_OK);
        for (size_t j = 0; j < d; j++) {
            memset(hit, 0, n);
            for (size_t i = 0; i < n; i++) {
                double v = u[i * d + j];
                assert_true(v > 0.0 && v < 1.0);
                size_t m = (size_t)(v * (double)n);
                if (m >= n)
                    m = n - 1;
                /* the stratum by its bounds, as the sampler defines them */
                while (m > 0 && v < (double)m / (double)n)
                    m--;
                while (m + 1 < n && v >= (double)(m + 1) / (double)n)
                    m++;
                assert_true(v >= (double)m / (double)n && v < (double)(m + 1) / (double)n);
                assert_int_equal(hit[m], 0);
                hit[m] = 1;
            }
        }
        free(u);
        free(hit);
    }
    double u[4];
    assert_int_equal(gb_lhs(0, 2, 1, u), GB_EINVAL);
    assert_int_equal(gb_lhs(2, 0, 1, u), GB_EINVAL);
    assert_int_equal(gb_lhs(2, 2, 1, NULL), GB_EINVAL);
    assert_int_equal(gb_lhs(SIZE_MAX / 2, 4, 1, u), GB_ENOMEM);
}

static void test_reproducible(void **state)
{
    (void)state;
    const size_t n = 50, d = 4;
    double a[200], b[200], c[200];
    assert_int_equal(gb_lhs(n, d, 12345, a), GB_OK);
    assert_int_equal(gb_lhs(n, d, 12345, b), GB_OK);
    assert_memory_equal(a, b, sizeof a);
    assert_int_equal(gb_lhs(n, d, 12346, c), GB_OK);
    size_t same = 0;
    for (size_t i = 0; i < n * d; i++)
        same += a[i] == c[i];
    assert_int_equal(same, 0);
    /* the portable answer: seed 1's first point, as any machine must draw it (gb_rng
     * is xoshiro256** over 64-bit integers; the division by n is correctly rounded) */
    double one[2];
    assert_int_equal(gb_lhs(1, 2, 1, one), GB_OK);
    gb_rng r;
    gb_rng_seed(&r, 1, GB_SAMPLE_STREAM_LHS);
    double j0 = gb_sample_uniform(&r), j1 = gb_sample_uniform(&r);
    assert_true(one[0] == j0 && one[1] == j1);
    /* Saltelli's design: A and B are the LHS's halves; AB_i is A with B's column i */
    const size_t sn = 8, sd = 3, rows = gb_saltelli_rows(sn, sd);
    double *s = malloc(rows * sd * sizeof *s), *l = malloc(sn * 2 * sd * sizeof *l);
    assert_int_equal(gb_saltelli_design(sn, sd, 9, s), GB_OK);
    assert_int_equal(gb_lhs(sn, 2 * sd, 9, l), GB_OK);
    for (size_t j = 0; j < sn; j++)
        for (size_t i = 0; i < sd; i++) {
            assert_true(s[j * sd + i] == l[j * 2 * sd + i]);
            assert_true(s[(sn + j) * sd + i] == l[j * 2 * sd + sd + i]);
            for (size_t c2 = 0; c2 < sd; c2++)
                assert_true(s[((2 + i) * sn + j) * sd + c2] ==
                            (c2 == i ? l[j * 2 * sd + sd + c2] : l[j * 2 * sd + c2]));
        }
    free(s);
    free(l);
    /* the unbiased integer draw stays in range */
    gb_rng_seed(&r, 3, 0);
    for (int i = 0; i < 1000; i++)
        assert_true(gb_sample_below(&r, 7) < 7);
    assert_int_equal(gb_sample_below(&r, 0), 0);
    assert_int_equal(gb_sample_below(&r, 1), 0);
}

/* ---- the normal quantile ------------------------------------------------------------- */

/* scipy.stats.norm.ppf(p), printed with %.17g by scipy 1.10.1:
 *   for p in ps: print("{%.17g, %.17g}," % (p, norm.ppf(p))) */
static const double PPF[][2] = {
    {1e-300, -37.047096299361201},
    {9.9999999999999998e-201, -30.205594179579641},
    {1e-100, -21.273453560965322},
    {1e-50, -14.933337534788487},
    {9.9999999999999995e-21, -9.2623400897984087},
    {1e-10, -6.3613409024040557},
    {9.9999999999999995e-07, -4.7534243088228987},
    {0.0001, -3.7190164854556804},
    {0.001, -3.0902323061678132},
    {0.01, -2.3263478740408408},
    {0.02, -2.053748910631823},
    {0.024250000000000001, -1.9729610513118849},
    {0.024299999999999999, -1.9720841590292884},
    {0.050000000000000003, -1.6448536269514729},
    {0.10000000000000001, -1.2815515655446004},
    {0.20000000000000001, -0.84162123357291418},
    {0.29999999999999999, -0.52440051270804089},
    {0.40000000000000002, -0.25334710313579972},
    {0.45000000000000001, -0.12566134685507402},
    {0.48999999999999999, -0.02506890825871106},
    {0.49999900000000003, -2.5066282745665593e-06},
    {0.49999999989999999, -2.5066284820303539e-10},
    {0.5, 0},
    {0.50000000010000001, 2.5066284820303539e-10},
    {0.50000100000000003, 2.5066282747057052e-06},
    {0.51000000000000001, 0.02506890825871106},
    {0.59999999999999998, 0.25334710313579972},
    {0.69999999999999996, 0.52440051270804067},
    {0.80000000000000004, 0.8416212335729143},
    {0.90000000000000002, 1.2815515655446004},
    {0.94999999999999996, 1.6448536269514722},
    {0.97575000000000001, 1.9729610513118849},
    {0.97999999999999998, 2.0537489106318225},
    {0.98999999999999999, 2.3263478740408408},
    {0.999, 3.0902323061678132},
    {0.99990000000000001, 3.7190164854557088},
    {0.99999899999999997, 4.7534243088170873},
    {0.99999999989999999, 6.3613408896974217},
    {0.999999999999999, 7.9414444874159793},
};

static void test_normal_quantile(void **state)
{
    (void)state;
    double worst = 0.0;
    for (size_t i = 0; i < sizeof PPF / sizeof PPF[0]; i++) {
        double x = gb_normal_quantile(PPF[i][0]), want = PPF[i][1];
        double rel = want == 0.0 ? fabs(x) : fabs(x - want) / fabs(want);
        worst = fmax(worst, rel);
        if (!(rel <= 1e-9))
            fail_msg("ppf(%.17g) = %.17g, scipy %.17g (relative %.3g)", PPF[i][0], x, want, rel);
    }
    print_message("normal quantile vs scipy: worst relative difference %.3g over %zu points\n",
                  worst, sizeof PPF / sizeof PPF[0]);
    /* Phi(Phi^-1(p)) = p over a fine grid, and the symmetry */
    for (int i = 1; i < 1000; i++) {
        double p = i / 1000.0;
        assert_close(gb_normal_cdf(gb_normal_quantile(p)), p, 0, 1e-13);
    }
    assert_true(gb_normal_quantile(0.5) == 0.0);
    assert_true(gb_normal_quantile(0.25) == -gb_normal_quantile(0.75));
    assert_true(isinf(gb_normal_quantile(0.0)) && gb_normal_quantile(0.0) < 0);
    assert_true(isinf(gb_normal_quantile(1.0)) && gb_normal_quantile(1.0) > 0);
    assert_true(isnan(gb_normal_quantile(-0.1)) && isnan(gb_normal_quantile(1.5)) &&
                isnan(gb_normal_quantile(NAN)));
}

/* ---- distributions ------------------------------------------------------------------- */

static void test_distributions(void **state)
{
    (void)state;
    gb_dist d;
    assert_int_equal(gb_dist_parse("normal:0.05:0.005", &d), GB_OK);
    assert_int_equal(d.kind, GB_DIST_NORMAL);
    assert_true(d.a == 0.05 && d.b == 0.005);
    assert_close(gb_dist_quantile(&d, 0.975), 0.05 + 0.005 * 1.959963984540054, 1e-15, 0);
    assert_true(gb_dist_quantile(&d, 0.5) == 0.05);
    /* truncated at 6 SD: far tails land on the bounds */
    assert_true(gb_dist_quantile(&d, 1e-12) == 0.05 - 6 * 0.005);
    double lo, hi, m, sd;
    gb_dist_support(&d, &lo, &hi);
    assert_true(lo == 0.05 - 6 * 0.005 && hi == 0.05 + 6 * 0.005);
    gb_dist_moments(&d, &m, &sd);
    assert_true(m == 0.05 && sd == 0.005);
    assert_int_equal(gb_dist_parse(" uniform : 4 : 12 ", &d), GB_OK);
    assert_int_equal(d.kind, GB_DIST_UNIFORM);
    assert_true(gb_dist_quantile(&d, 0.25) == 6.0);
    assert_true(isnan(gb_dist_quantile(&d, 0.0)) && isnan(gb_dist_quantile(&d, 1.0)));
    gb_dist_moments(&d, &m, &sd);
    assert_close(sd, 8 / sqrt(12.0), 1e-15, 0);
    /* the spec round-trips exactly */
    char buf[96];
    gb_dist e;
    assert_int_equal(gb_dist_parse("normal:0.1:0.030000000000000002", &d), GB_OK);
    assert_int_equal(gb_dist_format(&d, buf, sizeof buf), GB_OK);
    assert_int_equal(gb_dist_parse(buf, &e), GB_OK);
    assert_true(e.kind == d.kind && e.a == d.a && e.b == d.b);
    assert_int_equal(gb_dist_format(&d, buf, 4), GB_EINVAL);
    /* refusals, each with its reason */
    static const struct { const char *spec, *says; } bad[] = {
        {"normal:0.05:0", "SD must be > 0"},
        {"normal:0.05:-1", "SD must be > 0"},
        {"uniform:3:3", "LO must be < HI"},
        {"uniform:4:1", "LO must be < HI"},
        {"gamma:1:2", "not normal:MEAN:SD or uniform:LO:HI"},
        {"normal:1", "two numbers"},
        {"normal:1:2:3", "two numbers"},
        {"normal:x:2", "MEAN is not a finite number"},
        {"uniform:0:inf", "HI is not a finite number"},
        {"uniform::1", "LO is not a finite number"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(gb_dist_parse(bad[i].spec, &d), GB_EINVAL);
        if (strstr(gb_error_message(), bad[i].says) == NULL)
            fail_msg("'%s': message '%s' lacks '%s'", bad[i].spec, gb_error_message(), bad[i].says);
    }
}

/* ---- bands --------------------------------------------------------------------------- */

static void test_bands(void **state)
{
    (void)state;
    /* 1..21 shuffled, with a NAN: h = 20 p, so p5 = 2, p50 = 11, p95 = 20 */
    double y[22];
    for (int i = 0; i < 21; i++)
        y[i] = (double)((i * 8) % 21 + 1);
    y[21] = NAN;
    gb_sample_band b;
    assert_int_equal(gb_sample_band_compute(y, 22, &b), GB_OK);
    assert_int_equal(b.n, 21);
    assert_true(b.min == 1 && b.p5 == 2 && b.p50 == 11 && b.p95 == 20 && b.max == 21);
    assert_close(b.mean, 11.0, 1e-12, 0);
    assert_close(b.sd, sqrt(21.0 * 22.0 / 12.0), 1e-12, 0); /* 1..n: variance n (n + 1) / 12 */
    /* interpolation between order statistics: 4 values, h = 3 p */
    double z[4] = {10, 0, 30, 20};
    assert_int_equal(gb_sample_band_compute(z, 4, &b), GB_OK);
    assert_close(b.p5, 1.5, 1e-12, 0);
    assert_close(b.p95, 28.5, 1e-12, 0);
    assert_close(b.p50, 15.0, 1e-12, 0);
    assert_int_equal(gb_sample_band_compute(z, 0, &b), GB_OK);
    assert_true(b.n == 0 && isnan(b.p50));
    assert_int_equal(gb_sample_band_compute(NULL, 3, &b), GB_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ishigami_closed_form),
        cmocka_unit_test(test_sobol_inert_inputs),
        cmocka_unit_test(test_lhs_strata),
        cmocka_unit_test(test_reproducible),
        cmocka_unit_test(test_normal_quantile),
        cmocka_unit_test(test_distributions),
        cmocka_unit_test(test_bands),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
