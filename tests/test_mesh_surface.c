/* The mesh stiffness surface k_m(p, delta) (docs/model.md): exact at the nodes,
 * periodic in p, clamped in delta, zero on contact loss, C1, derivatives that match
 * finite differences, no overshoot at a tooth-engagement step, convergence on a smooth
 * function, the long-form CSV round trip and every way a surface file can be wrong. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/mesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An uneven 7 x 5 grid with arbitrary positive values. */
static const double P7[7] = { 0.0, 0.09, 0.25, 0.33, 0.5, 0.71, 0.9 };
static const double D5[5] = { 1e-8, 5e-8, 1.2e-7, 4e-7, 1e-6 };
static double K75[35];

static void fill_k75(void)
{
    gb_test_rng r;
    gb_test_rng_seed(&r, 7);
    for (size_t i = 0; i < 35; i++)
        K75[i] = 1e8 * (1.0 + 9.0 * gb_test_rng_uniform(&r));
}

static gb_mesh_surface *make75(void)
{
    fill_k75();
    gb_mesh_surface *s = gb_mesh_surface_create(P7, 7, D5, 5, K75);
    assert_non_null(s);
    return s;
}

static void grid_values_are_reproduced_exactly(void **state)
{
    (void)state;
    gb_mesh_surface *s = make75();
    for (size_t i = 0; i < 7; i++)
        for (size_t j = 0; j < 5; j++) {
            double k = gb_mesh_surface_eval(s, P7[i], D5[j], NULL, NULL);
            if (k != K75[i * 5 + j])
                fail_msg("node (%zu, %zu): %.17g != %.17g", i, j, k, K75[i * 5 + j]);
        }
    size_t np, nd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(s, &np, &nd, &p, &d, &k);
    assert_int_equal(np, 7);
    assert_int_equal(nd, 5);
    assert_memory_equal(p, P7, sizeof P7);
    assert_memory_equal(d, D5, sizeof D5);
    assert_memory_equal(k, K75, sizeof K75);
    gb_mesh_surface_destroy(s);
}

static void periodic_in_pitch(void **state)
{
    (void)state;
    gb_mesh_surface *s = make75();
    gb_test_rng r;
    gb_test_rng_seed(&r, 11);
    for (int n = 0; n < 200; n++) {
        double p = gb_test_rng_uniform(&r), d = 1e-8 + 1e-6 * gb_test_rng_uniform(&r);
        double dp0, dd0, dp1, dd1;
        double k0 = gb_mesh_surface_eval(s, p, d, &dp0, &dd0);
        /* p + 1, p - 1, p + 7 differ from p by the rounding of the shift only */
        const double shifts[] = { 1.0, -1.0, 7.0, -3.0 };
        for (size_t q = 0; q < 4; q++) {
            double k1 = gb_mesh_surface_eval(s, p + shifts[q], d, &dp1, &dd1);
            assert_close(k1, k0, 0.0, 1e-12);
            assert_close(dp1, dp0, 1e-12 * fabs(k0) * 100.0, 1e-9);
            assert_close(dd1, dd0, 0.0, 1e-9);
        }
    }
    /* the wrap cell between the last node and 1 + the first is interpolated too:
     * continuity at p -> 1 and p -> 0 */
    for (size_t j = 0; j < 5; j++) {
        double a = gb_mesh_surface_eval(s, 1.0 - 1e-12, D5[j], NULL, NULL);
        double b = gb_mesh_surface_eval(s, 0.0, D5[j], NULL, NULL);
        assert_close(a, b, 0.0, 1e-9);
    }
    gb_mesh_surface_destroy(s);
}

static void derivatives_match_finite_differences(void **state)
{
    (void)state;
    gb_mesh_surface *s = make75();
    gb_test_rng r;
    gb_test_rng_seed(&r, 5);
    for (int n = 0; n < 500; n++) {
        double p = gb_test_rng_uniform(&r);
        double d = D5[0] + (D5[4] - D5[0]) * (0.001 + 0.998 * gb_test_rng_uniform(&r));
        double dkp, dkd;
        gb_mesh_surface_eval(s, p, d, &dkp, &dkd);
        /* central differences: truncation h^2 f'''/6 with cells >= 0.08 in p and
         * >= 4e-8 m in delta is below 1e-7 relative; rounding eps k / h ~ 1e-9 */
        double hp = 1e-7, hd = 1e-15;
        double fp = (gb_mesh_surface_eval(s, p + hp, d, NULL, NULL) -
                     gb_mesh_surface_eval(s, p - hp, d, NULL, NULL)) / (2 * hp);
        double fd = (gb_mesh_surface_eval(s, p, d + hd, NULL, NULL) -
                     gb_mesh_surface_eval(s, p, d - hd, NULL, NULL)) / (2 * hd);
        /* scale: k ~ 1e9 N/m over cells of 0.08 -> dk/dp up to ~1e11 */
        assert_close(dkp, fp, 1e-6 * 1e10, 1e-5);
        assert_close(dkd, fd, 1e-6 * 1e9 / 4e-8, 1e-5);
    }
    gb_mesh_surface_destroy(s);
}

static void clamped_outside_the_delta_range(void **state)
{
    (void)state;
    gb_mesh_surface *s = make75();
    const double ps[] = { 0.0, 0.17, 0.33, 0.95 };
    for (size_t q = 0; q < 4; q++) {
        double dp, dd, dpe, dde;
        double lo = gb_mesh_surface_eval(s, ps[q], D5[0], &dpe, NULL);
        double k = gb_mesh_surface_eval(s, ps[q], 0.3 * D5[0], &dp, &dd);
        assert_true(k == lo);
        assert_true(dd == 0.0);
        assert_close(dp, dpe, 0.0, 1e-12);
        double hi = gb_mesh_surface_eval(s, ps[q], D5[4], &dpe, &dde);
        k = gb_mesh_surface_eval(s, ps[q], 1.0, &dp, &dd);
        assert_true(k == hi);
        assert_true(dd == 0.0);
        /* on the edge itself: the one-sided slope from inside */
        double hd = 1e-6 * (D5[4] - D5[3]);
        double fd = (hi - gb_mesh_surface_eval(s, ps[q], D5[4] - hd, NULL, NULL)) / hd;
        assert_close(dde, fd, 1e-4 * 1e9 / 4e-8, 1e-4);
        assert_close(dp, dpe, 0.0, 1e-12);
        assert_true(gb_mesh_surface_eval(s, ps[q], INFINITY, NULL, NULL) == hi);
    }
    gb_mesh_surface_destroy(s);
}

static void contact_loss_and_nan(void **state)
{
    (void)state;
    gb_mesh_surface *s = make75();
    double dp = 1, dd = 1;
    assert_true(gb_mesh_surface_eval(s, 0.3, 0.0, &dp, &dd) == 0.0);
    assert_true(dp == 0.0 && dd == 0.0);
    assert_true(gb_mesh_surface_eval(s, 0.3, -1e-9, NULL, NULL) == 0.0);
    assert_true(gb_mesh_surface_eval(s, 0.3, -INFINITY, NULL, NULL) == 0.0);
    assert_true(gb_mesh_surface_eval(s, 0.3, 1e-300, NULL, NULL) > 0.0);
    /* the force k * delta is continuous through 0 */
    assert_true(gb_mesh_surface_eval(s, 0.3, 1e-300, NULL, NULL) * 1e-300 < 1e-280);
    assert_true(isnan(gb_mesh_surface_eval(s, 0.3, NAN, &dp, &dd)));
    assert_true(isnan(dp) && isnan(dd));
    assert_true(isnan(gb_mesh_surface_eval(s, NAN, 1e-7, NULL, NULL)));
    assert_true(isnan(gb_mesh_surface_eval(s, INFINITY, 1e-7, NULL, NULL)));
    /* very large and tiny negative p stay in range */
    assert_true(gb_mesh_surface_eval(s, 1e15 + 0.25, 1e-7, NULL, NULL) > 0.0);
    assert_true(gb_mesh_surface_eval(s, -1e-20, 1e-7, NULL, NULL) > 0.0);
    gb_mesh_surface_destroy(s);
}

/* Value and both derivatives are continuous across every cell boundary (C1): the
 * jump over 2 eps is O(eps * second derivative), taken here with eps = 1e-9 of the
 * cell width and a bound of 1e-5 relative. */
static void c1_across_cell_boundaries(void **state)
{
    (void)state;
    gb_mesh_surface *s = make75();
    const double dmid[] = { 3e-8, 2e-7, 7e-7 };
    for (size_t i = 0; i < 7; i++)
        for (size_t q = 0; q < 3; q++) {
            double e = 1e-10;
            double pa = P7[i] - e, pb = P7[i] + e;
            double dpa, dda, dpb, ddb;
            double ka = gb_mesh_surface_eval(s, pa, dmid[q], &dpa, &dda);
            double kb = gb_mesh_surface_eval(s, pb, dmid[q], &dpb, &ddb);
            assert_close(ka, kb, 0.0, 1e-7);
            assert_close(dpa, dpb, 1e-5 * 1e10, 1e-5);
            assert_close(dda, ddb, 1e-5 * 1e9 / 4e-8, 1e-5);
        }
    const double pmid[] = { 0.05, 0.3, 0.6, 0.95 };
    for (size_t j = 1; j < 4; j++)
        for (size_t q = 0; q < 4; q++) {
            double e = 1e-9 * (D5[j] - D5[j - 1]);
            double dpa, dda, dpb, ddb;
            double ka = gb_mesh_surface_eval(s, pmid[q], D5[j] - e, &dpa, &dda);
            double kb = gb_mesh_surface_eval(s, pmid[q], D5[j] + e, &dpb, &ddb);
            assert_close(ka, kb, 0.0, 1e-7);
            assert_close(dpa, dpb, 1e-5 * 1e10, 1e-5);
            assert_close(dda, ddb, 1e-5 * 1e9 / 4e-8, 1e-5);
        }
    gb_mesh_surface_destroy(s);
}

static void constant_surface(void **state)
{
    (void)state;
    gb_mesh_surface *s = gb_mesh_surface_constant(3.5e8);
    assert_non_null(s);
    const double ps[] = { 0.0, 0.3, 0.999, -2.5, 17.25 };
    const double ds[] = { 1e-12, 1e-7, GB_MESH_CONSTANT_DELTA_M, 1e-3, 1.0 };
    for (size_t a = 0; a < 5; a++)
        for (size_t b = 0; b < 5; b++) {
            double dp, dd;
            assert_true(gb_mesh_surface_eval(s, ps[a], ds[b], &dp, &dd) == 3.5e8);
            assert_true(dp == 0.0 && dd == 0.0);
        }
    assert_true(gb_mesh_surface_eval(s, 0.2, 0.0, NULL, NULL) == 0.0);
    size_t np, nd;
    gb_mesh_surface_grid(s, &np, &nd, NULL, NULL, NULL);
    assert_int_equal(np, 1);
    assert_int_equal(nd, 1);
    gb_mesh_surface_destroy(s);
    const double *gp = P7;
    gb_mesh_surface_grid(NULL, &np, &nd, &gp, NULL, NULL);
    assert_true(np == 0 && nd == 0 && gp == NULL);
    /* a grid constant in one direction is constant in that direction */
    const double p1 = 0.4, d3[3] = { 1e-7, 2e-7, 4e-7 }, k3[3] = { 1e8, 2e8, 3e8 };
    s = gb_mesh_surface_create(&p1, 1, d3, 3, k3);
    assert_non_null(s);
    for (size_t b = 0; b < 3; b++)
        assert_true(gb_mesh_surface_eval(s, 0.77, d3[b], NULL, NULL) == k3[b]);
    gb_mesh_surface_destroy(s);
    assert_null(gb_mesh_surface_constant(0.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_constant(NAN));
    assert_null(gb_mesh_surface_constant(-1e8));
    assert_null(gb_mesh_surface_constant(INFINITY));
    gb_mesh_surface_destroy(NULL);
}

/* A surface linear in delta is reproduced exactly in delta (Steffen slopes are exact
 * for linear data), whatever its shape in p. */
static void linear_in_delta_is_exact(void **state)
{
    (void)state;
    double k[35];
    for (size_t i = 0; i < 7; i++)
        for (size_t j = 0; j < 5; j++)
            k[i * 5 + j] = (2.0 + sin(2 * M_PI * P7[i])) * 1e8 * (1.0 + D5[j] / 1e-7);
    gb_mesh_surface *s = gb_mesh_surface_create(P7, 7, D5, 5, k);
    assert_non_null(s);
    for (size_t i = 0; i < 7; i++)
        for (double d = D5[0]; d <= D5[4]; d = d * 1.37 > D5[4] && d < D5[4] ? D5[4] : d * 1.37) {
            double dd;
            double v = gb_mesh_surface_eval(s, P7[i], d, NULL, &dd);
            double a = (2.0 + sin(2 * M_PI * P7[i])) * 1e8;
            assert_close(v, a * (1.0 + d / 1e-7), 0.0, 1e-13);
            assert_close(dd, a / 1e-7, 0.0, 1e-11);
        }
    gb_mesh_surface_destroy(s);
}

/* A strongly uneven grid (cells from 1e-9 m to 1e-4 m: many cells share a lookup
 * bucket) still finds every cell: exact at the nodes, and exact everywhere for data
 * linear in delta and p-independent. */
static void uneven_grid_lookup(void **state)
{
    (void)state;
    enum { ND = 60 };
    double d[ND], k[3 * ND];
    const double p[3] = { 0.0, 0.2, 0.7 };
    for (size_t j = 0; j < ND; j++)
        d[j] = 1e-9 * pow(1e6, (double)j / (ND - 1));
    for (size_t i = 0; i < 3; i++)
        for (size_t j = 0; j < ND; j++)
            k[i * ND + j] = 1e8 + 1e14 * d[j];
    gb_mesh_surface *s = gb_mesh_surface_create(p, 3, d, ND, k);
    assert_non_null(s);
    for (size_t i = 0; i < 3; i++)
        for (size_t j = 0; j < ND; j++)
            assert_true(gb_mesh_surface_eval(s, p[i], d[j], NULL, NULL) == k[i * ND + j]);
    for (int n = 0; n < 2000; n++) {
        double dd = 1e-9 * pow(1e6, (n + 0.5) / 2000.0), g;
        double v = gb_mesh_surface_eval(s, n / 2000.0, dd, NULL, &g);
        assert_close(v, 1e8 + 1e14 * dd, 0.0, 1e-12);
        assert_close(g, 1e14, 0.0, 1e-7);
    }
    gb_mesh_surface_destroy(s);
}

/* The tooth-engagement step (double -> triple contact) does not ring: along every
 * grid line the surface stays within its data, and it is positive everywhere. */
static void no_overshoot_at_a_step(void **state)
{
    (void)state;
    enum { NP = 24, ND = 6 };
    double p[NP], d[ND], k[NP * ND];
    for (size_t i = 0; i < NP; i++)
        p[i] = (double)i / NP;
    for (size_t j = 0; j < ND; j++)
        d[j] = 1e-7 * (double)(j + 1);
    for (size_t i = 0; i < NP; i++)
        for (size_t j = 0; j < ND; j++)
            k[i * ND + j] = (p[i] < 1.0 / 3.0 ? 2.0 : 3.0) * 1e8 * sqrt(d[j] / 1e-7);
    gb_mesh_surface *s = gb_mesh_surface_create(p, NP, d, ND, k);
    assert_non_null(s);
    for (size_t j = 0; j < ND; j++)
        for (int n = 0; n <= 4000; n++) {
            double v = gb_mesh_surface_eval(s, n / 4000.0, d[j], NULL, NULL);
            double lo = 2e8 * sqrt(d[j] / 1e-7), hi = 3e8 * sqrt(d[j] / 1e-7);
            assert_true(v >= lo * (1 - 1e-15) && v <= hi * (1 + 1e-15));
        }
    for (size_t i = 0; i < NP; i++)
        for (int n = 0; n <= 1000; n++) {
            double dd = d[0] + (d[ND - 1] - d[0]) * n / 1000.0;
            double v = gb_mesh_surface_eval(s, p[i], dd, NULL, NULL);
            double c = k[i * ND] / sqrt(d[0] / 1e-7);
            assert_true(v >= c * (1 - 1e-15) && v <= c * sqrt(d[ND - 1] / 1e-7) * (1 + 1e-15));
        }
    for (int a = 0; a < 300; a++)
        for (int b = 0; b < 50; b++)
            assert_true(gb_mesh_surface_eval(s, a / 300.0, d[0] + b * 1.1e-8, NULL, NULL) > 0.0);

    /* the zones of this surface: low on [0, 1/3), high on [1/3, 1) within a cell */
    gb_mesh_zone z[4];
    size_t nz = 0;
    assert_int_equal(gb_mesh_surface_zones(s, z, 4, &nz), GB_OK);
    assert_int_equal(nz, 2);
    const gb_mesh_zone *low = z[0].high ? &z[1] : &z[0], *high = z[0].high ? &z[0] : &z[1];
    assert_false(low->high);
    assert_true(high->high);
    /* the step lies between nodes 7/24 and 8/24 (up) and 23/24 and 1 (down) */
    assert_true(high->p_start > 7.0 / 24 && high->p_start < 8.0 / 24);
    assert_true(low->p_start > 23.0 / 24 || low->p_start < 1e-9);
    assert_close(high->p_start, low->p_end, 1e-15, 0.0);
    assert_true(low->mean_N_per_m < high->mean_N_per_m);
    gb_mesh_surface_destroy(s);

    /* a constant surface is one zone */
    s = gb_mesh_surface_constant(1e8);
    assert_int_equal(gb_mesh_surface_zones(s, z, 4, &nz), GB_OK);
    assert_int_equal(nz, 1);
    assert_true(z[0].p_start == 0.0 && z[0].p_end == 1.0);
    assert_close(z[0].mean_N_per_m, 1e8, 0.0, 1e-12);
    assert_int_equal(gb_mesh_surface_zones(s, NULL, 4, &nz), GB_EINVAL);
    gb_mesh_surface_destroy(s);
}

/* On a smooth periodic function the interpolation error falls at least like h^2. */
static double smooth_k(double p, double d)
{
    return 1e8 * (3.0 + sin(2 * M_PI * p) + 0.3 * cos(4 * M_PI * p)) * sqrt(d / 1e-7);
}

static double smooth_error(size_t np, size_t nd)
{
    double *p = malloc(np * sizeof *p), *d = malloc(nd * sizeof *d), *k = malloc(np * nd * sizeof *k);
    for (size_t i = 0; i < np; i++)
        p[i] = (double)i / (double)np;
    for (size_t j = 0; j < nd; j++)
        d[j] = 1e-7 + 9e-7 * (double)j / (double)(nd - 1);
    for (size_t i = 0; i < np; i++)
        for (size_t j = 0; j < nd; j++)
            k[i * nd + j] = smooth_k(p[i], d[j]);
    gb_mesh_surface *s = gb_mesh_surface_create(p, np, d, nd, k);
    assert_non_null(s);
    double err = 0.0;
    for (int a = 0; a < 200; a++)
        for (int b = 0; b < 50; b++) {
            double pp = (a + 0.37) / 200.0, dd = 1e-7 + 9e-7 * (b + 0.41) / 50.0;
            err = fmax(err, fabs(gb_mesh_surface_eval(s, pp, dd, NULL, NULL) / smooth_k(pp, dd) - 1.0));
        }
    gb_mesh_surface_destroy(s);
    free(p); free(d); free(k);
    return err;
}

static void converges_on_a_smooth_surface(void **state)
{
    (void)state;
    double e1 = smooth_error(12, 6), e2 = smooth_error(24, 11), e3 = smooth_error(48, 21);
    print_message("smooth surface: max relative error %.3g (12x6), %.3g (24x11), %.3g (48x21)\n",
                  e1, e2, e3);
    assert_true(e2 < e1 / 3.5);
    assert_true(e3 < e2 / 3.5);
    assert_true(e3 < 2e-3);
}

static void bad_grids_are_refused(void **state)
{
    (void)state;
    fill_k75();
    const double pbad[3] = { 0.0, 0.5, 0.5 }, pneg[3] = { -0.1, 0.2, 0.5 }, pone[3] = { 0.0, 0.5, 1.0 };
    const double dbad[2] = { 1e-7, 1e-7 }, dzero[2] = { 0.0, 1e-7 };
    double kbad[6] = { 1, 1, 1, 1, 1, 1 };
    assert_null(gb_mesh_surface_create(NULL, 7, D5, 5, K75));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_create(P7, 0, D5, 5, K75));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_create(P7, 7, D5, 0, K75));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_create(pbad, 3, D5, 2, kbad));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_create(pneg, 3, D5, 2, kbad));
    assert_null(gb_mesh_surface_create(pone, 3, D5, 2, kbad));
    assert_null(gb_mesh_surface_create(P7, 3, dbad, 2, kbad));
    assert_null(gb_mesh_surface_create(P7, 3, dzero, 2, kbad));
    kbad[4] = 0.0;
    assert_null(gb_mesh_surface_create(P7, 3, D5, 2, kbad));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    kbad[4] = NAN;
    assert_null(gb_mesh_surface_create(P7, 3, D5, 2, kbad));
    assert_non_null(strstr(gb_error_message(), "stiffness"));
}

/* ---- files ---------------------------------------------------------------------- */

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

static void round_trip_is_bit_exact(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    assert_non_null(dir);
    gb_mesh_surface *s = make75();
    const char *path = gb_test_path(dir, "surface.csv");
    assert_int_equal(gb_mesh_surface_write_comment(s, path, "made by a test\n\nsecond line"), GB_OK);
    gb_mesh_surface *t = gb_mesh_surface_load(path);
    assert_non_null(t);
    size_t np, nd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(t, &np, &nd, &p, &d, &k);
    assert_int_equal(np, 7);
    assert_int_equal(nd, 5);
    assert_memory_equal(p, P7, sizeof P7);
    assert_memory_equal(d, D5, sizeof D5);
    assert_memory_equal(k, K75, sizeof K75);
    for (int n = 0; n < 100; n++) {
        double pp = n / 100.0, dd = 1e-8 * (1 + n);
        assert_true(gb_mesh_surface_eval(s, pp, dd, NULL, NULL) == gb_mesh_surface_eval(t, pp, dd, NULL, NULL));
    }
    /* rewriting the loaded surface gives the same bytes */
    const char *path2 = gb_test_path(dir, "again.csv");
    assert_int_equal(gb_mesh_surface_write_comment(t, path2, "made by a test\n\nsecond line"), GB_OK);
    FILE *a = fopen(path, "rb"), *b = fopen(path2, "rb");
    int ca, cb;
    do {
        ca = fgetc(a);
        cb = fgetc(b);
        assert_int_equal(ca, cb);
    } while (ca != EOF);
    fclose(a);
    fclose(b);
    gb_mesh_surface_destroy(t);

    /* any row order, comments, blank lines and CRLF */
    write_text(gb_test_path(dir, "shuffled.csv"),
               "# a comment\r\n\xEF\xBB\xBF"
               "pitch_fraction, delta_m ,stiffness_N_per_m\r\n"
               "0.5,2e-7,4e8\r\n"
               "0,1e-7,1e8\r\n"
               "\r\n"
               "0.5,1e-7,3e8\r\n"
               "# between rows\n"
               "0,2e-7,2e8\n");
    t = gb_mesh_surface_load(gb_test_path(dir, "shuffled.csv"));
    /* the BOM is only skipped on the first line: here it follows a comment, so it is
     * part of the header and the header is wrong */
    assert_null(t);
    assert_int_equal(gb_error_code(), GB_EDATA);
    write_text(gb_test_path(dir, "shuffled.csv"),
               "\xEF\xBB\xBF# a comment\r\n"
               "pitch_fraction, delta_m ,stiffness_N_per_m\r\n"
               "0.5,2e-7,4e8\r\n"
               "0,1e-7,1e8\r\n"
               "\r\n"
               "0.5,1e-7,3e8\r\n"
               "# between rows\n"
               "0,2e-7,2e8\n");
    t = gb_mesh_surface_load(gb_test_path(dir, "shuffled.csv"));
    assert_non_null(t);
    gb_mesh_surface_grid(t, &np, &nd, &p, &d, &k);
    assert_int_equal(np, 2);
    assert_int_equal(nd, 2);
    assert_true(p[0] == 0.0 && p[1] == 0.5 && d[0] == 1e-7 && d[1] == 2e-7);
    assert_true(k[0] == 1e8 && k[1] == 2e8 && k[2] == 3e8 && k[3] == 4e8);
    gb_mesh_surface_destroy(t);

    /* writing into a missing folder fails cleanly */
    assert_int_equal(gb_mesh_surface_write(s, gb_test_path(dir, "no/such/dir.csv")), GB_ECANTCREAT);
    gb_mesh_surface_destroy(s);
    gb_test_rmtree(dir);
    free(dir);
}

typedef struct bad_case { const char *name, *text, *needle; } bad_case;

static void bad_files_are_refused(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    assert_non_null(dir);
    const char *hdr = "pitch_fraction,delta_m,stiffness_N_per_m\n";
    char buf[1024];
    const bad_case cases[] = {
        { "empty", "", "empty file" },
        { "comments only", "# nothing\n\n", "empty file" },
        { "header only", "@", "no data rows" },
        { "wrong header", "pitch,delta,k\n0,1e-7,1e8\n", "line 1: wrong header" },
        { "long-form header missing a column", "pitch_fraction,delta_m\n0,1e-7\n", "line 1: wrong header" },
        { "non-numeric", "@0,1e-7,1e8\n0.5,abc,1e8\n", "line 3: 'abc' is not a number" },
        { "NaN", "@0,1e-7,nan\n", "line 2: stiffness_N_per_m is not finite" },
        { "Inf", "@0,inf,1e8\n", "line 2: delta_m is not finite" },
        { "zero stiffness", "@0,1e-7,1e8\n0,2e-7,0\n", "line 3: stiffness 0 N/m is not positive" },
        { "negative stiffness", "@0,1e-7,-1e8\n", "line 2: stiffness -100000000 N/m is not positive" },
        { "non-positive delta", "@0,0,1e8\n", "line 2: compression 0 m is not positive" },
        { "pitch out of range", "@1,1e-7,1e8\n", "line 2: pitch fraction 1 is not in [0, 1)" },
        { "negative pitch", "@-0.1,1e-7,1e8\n", "line 2: pitch fraction -0.10000000000000001 is not in [0, 1)" },
        { "too few fields", "@0,1e-7\n", "line 2: missing value for 'stiffness_N_per_m'" },
        { "too many fields", "@0,1e-7,1e8,5\n", "line 2: more than 3 fields" },
        { "empty field", "@0,,1e8\n", "line 2: missing value for 'delta_m'" },
        { "duplicate", "@0,1e-7,1e8\n0,2e-7,2e8\n0.5,1e-7,1e8\n0.5,2e-7,2e8\n0,1e-7,1e8\n",
          "line 6: duplicate grid point (0, 9.9999999999999995e-08), first on line 2" },
        { "missing point", "@0,1e-7,1e8\n0,2e-7,2e8\n0.5,1e-7,1e8\n",
          "missing grid point (pitch_fraction 0.5, delta_m 1.9999999999999999e-07)" },
        { "missing point (uneven grid)", "@0,1e-7,1e8\n0.5,2e-7,2e8\n",
          "missing grid point (pitch_fraction 0, delta_m 1.9999999999999999e-07)" },
        /* grids that cannot describe the mesh over a pitch */
        { "one pitch position (a file cut after it)", "@0,1e-7,1e8\n0,2e-7,2e8\n",
          "1 pitch position (p = 0): at least 2 are needed" },
        { "a third of the pitch (cut)", "@0,1e-7,1e8\n0,2e-7,2e8\n0.1,1e-7,1e8\n0.1,2e-7,2e8\n"
          "0.2,1e-7,1e8\n0.2,2e-7,2e8\n0.3,1e-7,1e8\n0.3,2e-7,2e8\n",
          "the pitch positions stop at p = 0.3: the gap to the next pitch (p = 0 + 1) is 0.7 of "
          "the pitch, 7.0 times the largest gap between positions (0.1)" },
        { "near-duplicate pitch", "@0,1e-7,1e8\n0,2e-7,2e8\n1e-7,1e-7,1e8\n1e-7,2e-7,2e8\n"
          "0.5,1e-7,1e8\n0.5,2e-7,2e8\n", "pitch positions 0 and 9.9999999999999995e-08 are 1e-07 of a pitch apart" },
        { "one compression", "@0,1e-7,1e8\n0.5,1e-7,2e8\n",
          "one compression (delta_m 1e-07) per pitch position: at least 2 are needed" },
        { "near-duplicate compression", "@0,1e-7,1e8\n0,1.00000000000001e-7,2e8\n0.5,1e-7,1e8\n"
          "0.5,1.00000000000001e-7,2e8\n", "differ by less than 1e-9 of their value" },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const char *text = cases[c].text;
        if (text[0] == '@') {
            snprintf(buf, sizeof buf, "%s%s", hdr, text + 1);
            text = buf;
        }
        const char *path = gb_test_path(dir, "bad.csv");
        write_text(path, text);
        gb_error_clear();
        gb_mesh_surface *s = gb_mesh_surface_load(path);
        if (s != NULL)
            fail_msg("case '%s' was accepted", cases[c].name);
        if (gb_error_code() != GB_EDATA)
            fail_msg("case '%s': code %d (%s)", cases[c].name, gb_error_code(), gb_error_message());
        if (cases[c].needle != NULL && strstr(gb_error_message(), cases[c].needle) == NULL)
            fail_msg("case '%s': message '%s' lacks '%s'", cases[c].name, gb_error_message(), cases[c].needle);
        assert_non_null(strstr(gb_error_message(), "bad.csv"));
    }
    /* a line longer than any surface row, generated (a 1 GB line or /dev/zero is refused
     * after 65536 bytes, in bounded memory) */
    FILE *lf = fopen(gb_test_path(dir, "long.csv"), "wb");
    assert_non_null(lf);
    fputs(hdr, lf);
    for (int i = 0; i < 100000; i++)
        fputc(' ', lf);
    fputs("0,1e-7,1e8\n", lf);
    fclose(lf);
    assert_null(gb_mesh_surface_load(gb_test_path(dir, "long.csv")));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "long.csv' line 2: longer than 65536 bytes"));
    /* a NUL byte: not a text file */
    FILE *f = fopen(gb_test_path(dir, "bin.csv"), "wb");
    assert_non_null(f);
    fputs(hdr, f);
    fwrite("0,1e-7,1e8\n\0\1\n", 1, 14, f);
    fclose(f);
    assert_null(gb_mesh_surface_load(gb_test_path(dir, "bin.csv")));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "line 3: not a text file"));
    assert_null(gb_mesh_surface_load(gb_test_path(dir, "missing.csv")));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "cannot open"));
    assert_null(gb_mesh_surface_load(dir));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    gb_test_rmtree(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(grid_values_are_reproduced_exactly),
        cmocka_unit_test(periodic_in_pitch),
        cmocka_unit_test(derivatives_match_finite_differences),
        cmocka_unit_test(clamped_outside_the_delta_range),
        cmocka_unit_test(contact_loss_and_nan),
        cmocka_unit_test(c1_across_cell_boundaries),
        cmocka_unit_test(constant_surface),
        cmocka_unit_test(linear_in_delta_is_exact),
        cmocka_unit_test(uneven_grid_lookup),
        cmocka_unit_test(no_overshoot_at_a_step),
        cmocka_unit_test(converges_on_a_smooth_surface),
        cmocka_unit_test(bad_grids_are_refused),
        cmocka_unit_test(round_trip_is_bit_exact),
        cmocka_unit_test(bad_files_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
