/* Mesh stiffness from FE displacements (paper Eqs. 19-21, docs/model.md): synthetic FE
 * files made by a forward model (choose k(p, delta), compute the displacements that
 * give it) are turned back into the surface, exactly where the interpolation is exact
 * and within the cubic Hermite error bound where it is not; and every malformed file
 * is refused with GB_EDATA naming the line. */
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

/* The paper's gearbox (Tables 3 and 6), lambda from the radii. */
static gb_fe_geometry paper_geometry(void)
{
    gb_fe_geometry g = {
        .pressure_angle_rad = 20.0 * M_PI / 180.0,
        .lead_angle_rad = atan(1.0 * 45.2 / (30.0 * 16.0)),
        .worm_radius_m = 0.016, .gear_radius_m = 0.0452,
        .r_fe_worm_m = 1.0e-4, .r_fe_gear_m = 3.5e-4,
    };
    return g;
}

static const double TABLE5[7] = { 0.5, 2, 5, 8, 12, 15, 20 };

/* The displacements that give compression xr (Eq. 20), split between the DOFs like the
 * paper's Fig. 8: worm rotation first, then y translations and gear rotation. */
static void displacements(const gb_fe_geometry *g, double xr, double d[8])
{
    double c1 = cos(g->pressure_angle_rad) * sin(g->lead_angle_rad);
    double c2 = cos(g->pressure_angle_rad) * cos(g->lead_angle_rad);
    double c3 = sin(g->pressure_angle_rad);
    const double f_x = 0.05, f_y = 0.2, f_z = 0.05, f_tw = 0.55, f_tg = 0.15;
    d[0] = 0.6 * f_x * xr / c1;                                  /* xw */
    d[4] = -0.4 * f_x * xr / c1;                                 /* xg */
    d[1] = -0.5 * f_y * xr / c2;                                 /* yw */
    d[5] = 0.5 * f_y * xr / c2;                                  /* yg */
    d[2] = 0.7 * f_z * xr / c3;                                  /* zw */
    d[6] = -0.3 * f_z * xr / c3;                                 /* zg */
    d[3] = -f_tw * xr / (c1 * g->worm_radius_m) * g->r_fe_worm_m;  /* uthw */
    d[7] = -f_tg * xr / (c2 * g->gear_radius_m) * g->r_fe_gear_m;  /* uthg */
}

/* x_r(p, T) of a forward model. */
typedef double (*xr_fn)(double p, double T, const gb_fe_geometry *g);

static void write_fe(const char *path, const gb_fe_geometry *g, const double *ps, size_t np,
                     const double *ts, size_t nt, xr_fn xr)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "# synthetic FE file\npitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg\n");
    /* written torque-major, the reverse of the reader's order */
    for (size_t t = 0; t < nt; t++)
        for (size_t i = 0; i < np; i++) {
            double d[8];
            displacements(g, xr(ps[i], ts[t], g), d);
            fprintf(f, "%.17g,%.17g", ps[i], ts[t]);
            for (int q = 0; q < 8; q++)
                fprintf(f, ",%.17g", d[q]);
            fputc('\n', f);
        }
    assert_int_equal(fclose(f), 0);
}

static void compression_is_eq20(void **state)
{
    (void)state;
    gb_fe_geometry g = paper_geometry();
    double c1 = cos(g.pressure_angle_rad) * sin(g.lead_angle_rad);
    double c2 = cos(g.pressure_angle_rad) * cos(g.lead_angle_rad);
    double c3 = sin(g.pressure_angle_rad);
    /* each DOF alone: the coefficient of Eq. 20, rotations through Eq. 21 */
    const double expect[8] = { c1, -c2, c3, -c1 * 0.016 / 1e-4, -c1, c2, -c3, -c2 * 0.0452 / 3.5e-4 };
    for (int q = 0; q < 8; q++) {
        double d[8] = { 0 };
        d[q] = 1.0;
        assert_close(gb_fe_compression(&g, d), expect[q], 0.0, 1e-14);
    }
    /* the paper's numbers: C1 = 0.0881, C2 = 0.9356, C3 = 0.3420 */
    assert_close(c1, 0.0881, 1e-4, 0.0);
    assert_close(c2, 0.9356, 1e-4, 0.0);
    assert_close(c3, 0.3420, 1e-4, 0.0);
    /* the forward split gives back x_r */
    double d[8];
    displacements(&g, 3.7e-7, d);
    assert_close(gb_fe_compression(&g, d), 3.7e-7, 0.0, 1e-14);
}

/* Forward model A: T = R_w c(p) (b delta - a) (a stiffening contact with an offset
 * a / b: k = c (b - a / delta)). Linear data are interpolated exactly by Steffen
 * slopes, so the surface is exact at every FE position. */
static const double A_a = 20.0, A_b = 2e8;
static double c_step(double p)
{
    return p < 1.0 / 3.0 - 1e-12 ? 1.0 : 1.45 + 0.1 * sin(2 * M_PI * p);
}
static double xr_linear(double p, double T, const gb_fe_geometry *g)
{
    return (T / (g->worm_radius_m * c_step(p)) + A_a) / A_b;
}

static void exact_where_the_interpolation_is(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    gb_fe_geometry g = paper_geometry();
    double ps[12];
    for (int i = 0; i < 12; i++)
        ps[i] = i / 12.0;
    const char *path = gb_test_path(dir, "fe.csv");
    write_fe(path, &g, ps, 12, TABLE5, 7, xr_linear);

    gb_fe_point *pt = NULL;
    size_t n = 0, np = 0, nt = 0;
    assert_int_equal(gb_fe_read(path, &g, &pt, &n, &np, &nt), GB_OK);
    assert_int_equal(n, 84);
    assert_int_equal(np, 12);
    assert_int_equal(nt, 7);
    for (size_t i = 0; i < n; i++) {
        assert_close(pt[i].pitch_fraction, ps[i / 7], 0.0, 0.0);
        assert_close(pt[i].torque_Nm, TABLE5[i % 7], 0.0, 0.0);
        double xr = xr_linear(ps[i / 7], TABLE5[i % 7], &g);
        assert_close(pt[i].x_r_m, xr, 0.0, 1e-13);
        assert_close(pt[i].k_N_per_m, TABLE5[i % 7] / (0.016 * xr), 0.0, 1e-13);
        assert_true(pt[i].line >= 3);
    }
    free(pt);

    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 24, 9);
    assert_non_null(s);
    size_t sp, sd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(s, &sp, &sd, &p, &d, &k);
    assert_int_equal(sp, 24);
    assert_int_equal(sd, 9);
    /* delta spans the common range: the softest position's smallest compression to the
     * stiffest position's largest, log-spaced */
    double lo = xr_linear(0.0, 0.5, &g), hi = INFINITY;
    for (int i = 0; i < 12; i++)
        hi = fmin(hi, xr_linear(ps[i], 20.0, &g));
    assert_close(d[0], lo, 0.0, 1e-14);
    assert_close(d[8], hi, 0.0, 1e-14);
    for (size_t j = 1; j + 1 < 9; j++)
        assert_close(d[j] / d[j - 1], d[j + 1] / d[j], 0.0, 1e-12);
    for (size_t i = 0; i < 24; i++) {
        assert_close(p[i], i / 24.0, 0.0, 0.0);
        for (size_t j = 0; j < 9; j++) {
            double kv = k[i * 9 + j];
            if (i % 2 == 0) {
                /* an FE position: exact */
                assert_close(kv, c_step(p[i]) * (A_b - A_a / d[j]), 0.0, 1e-12);
            } else {
                /* between positions: within its neighbours (no overshoot) */
                double ka = c_step(p[i - 1]) * (A_b - A_a / d[j]);
                double kb = c_step(p[(i + 1) % 24]) * (A_b - A_a / d[j]);
                assert_true(kv >= fmin(ka, kb) * (1 - 1e-12) && kv <= fmax(ka, kb) * (1 + 1e-12));
            }
        }
    }
    gb_mesh_surface_destroy(s);
    gb_test_rmtree(dir);
    free(dir);
}

/* Forward model B, Hertzian like the shipped estimate: k = c(p) k0 sqrt(delta / d0),
 * so T = R_w c k0 delta^(3/2) / sqrt(d0), x_r = (T sqrt(d0) / (R_w c k0))^(2/3). */
static const double B_k0 = 3e8, B_d0 = 1e-6;
static double c_smooth(double p)
{
    return 1.0 + 0.3 * sin(2 * M_PI * p) + 0.1 * cos(4 * M_PI * p);
}
static double xr_hertz(double p, double T, const gb_fe_geometry *g)
{
    return B_d0 * pow(T / (g->worm_radius_m * c_smooth(p) * B_k0 * B_d0), 2.0 / 3.0);
}

/* Bound on |T_interp - T| for a cubic Hermite whose node slopes come from 3-point
 * parabolas (Steffen's formulas when its limiter is inactive): the slope errors are
 * h0 h1 |T'''| / 6 inside and h0 (h0 + h1) |T'''| / 6 at the ends; a slope error e
 * moves the curve by at most (4/27) h e; exact slopes leave h^4 |T''''| / 384. For
 * T = A x^(3/2): |T'''| = (3/8) A x^(-3/2), |T''''| = (9/16) A x^(-5/2), largest at the
 * left end of the interval used. */
static double hermite_bound(const double *x, size_t n, double A, double xq)
{
    size_t c = 0;
    while (c + 2 < n && x[c + 1] < xq)
        c++;
    double m3 = 0.375 * A * pow(x[c > 0 ? c - 1 : 0], -1.5);
    double m4 = 0.5625 * A * pow(x[c], -2.5);
    double e[2];
    for (int s = 0; s < 2; s++) {
        size_t i = c + (size_t)s;
        double h0, h1;
        if (i == 0) {
            h0 = x[1] - x[0]; h1 = x[2] - x[1];
            e[s] = h0 * (h0 + h1) / 6.0 * 0.375 * A * pow(x[0], -1.5);
        } else if (i == n - 1) {
            h0 = x[n - 1] - x[n - 2]; h1 = x[n - 2] - x[n - 3];
            e[s] = h0 * (h0 + h1) / 6.0 * 0.375 * A * pow(x[n - 3], -1.5);
        } else {
            h0 = x[i] - x[i - 1]; h1 = x[i + 1] - x[i];
            e[s] = h0 * h1 / 6.0 * 0.375 * A * pow(x[i - 1], -1.5);
        }
    }
    (void)m3;
    double h = x[c + 1] - x[c];
    return 4.0 / 27.0 * h * (e[0] + e[1]) + pow(h, 4) * m4 / 384.0;
}

static void hertzian_within_the_interpolation_bound(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    gb_fe_geometry g = paper_geometry();
    double ps[12];
    for (int i = 0; i < 12; i++)
        ps[i] = i / 12.0;
    const char *path = gb_test_path(dir, "fe.csv");
    write_fe(path, &g, ps, 12, TABLE5, 7, xr_hertz);
    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 48, 16);
    assert_non_null(s);
    size_t sp, sd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(s, &sp, &sd, &p, &d, &k);
    double worst = 0.0, ratio = 0.0, tolmax = 0.0;
    for (size_t i = 0; i < 48; i += 4) {           /* the FE positions */
        double c = c_smooth(p[i]);
        double A = g.worm_radius_m * c * B_k0 / sqrt(B_d0);
        double x[7];
        for (int t = 0; t < 7; t++)
            x[t] = xr_hertz(p[i], TABLE5[t], &g);
        /* Steffen's limiter is inactive on this convex data: |p_i| <= 2 min(s0, s1) */
        for (int t = 1; t < 6; t++) {
            double s0 = (TABLE5[t] - TABLE5[t - 1]) / (x[t] - x[t - 1]);
            double s1 = (TABLE5[t + 1] - TABLE5[t]) / (x[t + 1] - x[t]);
            double h0 = x[t] - x[t - 1], h1 = x[t + 1] - x[t];
            double pm = (s0 * h1 + s1 * h0) / (h0 + h1);
            assert_true(pm <= 2.0 * fmin(s0, s1));
        }
        for (size_t j = 0; j < 16; j++) {
            double truth = c * B_k0 * sqrt(d[j] / B_d0);
            double tol = hermite_bound(x, 7, A, d[j]) / (g.worm_radius_m * d[j]);
            assert_close(k[i * 16 + j], truth, tol, 1e-13);
            ratio = fmax(ratio, fabs(k[i * 16 + j] - truth) / tol);
            tolmax = fmax(tolmax, tol / truth);
            worst = fmax(worst, fabs(k[i * 16 + j] / truth - 1.0));
        }
    }
    print_message("hertzian 12 x 7: worst relative error at the FE positions %.2g (bound up to %.2g, error/bound <= %.2f)\n", worst, tolmax, ratio);
    gb_mesh_surface_destroy(s);
    gb_test_rmtree(dir);
    free(dir);
}

/* Between positions: the periodic interpolation error falls like h^2 or faster as the
 * FE positions are refined (the delta direction is exact with model A's linear T). */
static double c_wave(double p) { return 1.0 + 0.3 * sin(2 * M_PI * p); }
static double xr_wave(double p, double T, const gb_fe_geometry *g)
{
    return (T / (g->worm_radius_m * c_wave(p)) + A_a) / A_b;
}

static double wave_error(const char *dir, size_t npos)
{
    gb_fe_geometry g = paper_geometry();
    double ps[48];
    for (size_t i = 0; i < npos; i++)
        ps[i] = (double)i / (double)npos;
    const char *path = gb_test_path(dir, "wave.csv");
    write_fe(path, &g, ps, npos, TABLE5, 7, xr_wave);
    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 96, 5);
    assert_non_null(s);
    size_t sp, sd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(s, &sp, &sd, &p, &d, &k);
    double err = 0.0;
    for (size_t i = 0; i < sp; i++)
        for (size_t j = 0; j < sd; j++)
            err = fmax(err, fabs(k[i * sd + j] / (c_wave(p[i]) * (A_b - A_a / d[j])) - 1.0));
    gb_mesh_surface_destroy(s);
    return err;
}

static void converges_between_positions(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    double e12 = wave_error(dir, 12), e24 = wave_error(dir, 24), e48 = wave_error(dir, 48);
    print_message("between positions: %.3g (12), %.3g (24), %.3g (48)\n", e12, e24, e48);
    assert_true(e24 < e12 / 3.5);
    assert_true(e48 < e24 / 3.5);
    gb_test_rmtree(dir);
    free(dir);
}

/* p = 1 is p = 0 one pitch later. */
static double fold_scale = 1.0;
static double xr_fold(double p, double T, const gb_fe_geometry *g)
{
    double c = c_wave(p) * (p == 1.0 ? fold_scale : 1.0);
    return (T / (g->worm_radius_m * c) + A_a) / A_b;
}

static void position_one_is_position_zero(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    gb_fe_geometry g = paper_geometry();
    const char *path = gb_test_path(dir, "fold.csv");
    double ps[12];
    for (int i = 0; i < 12; i++)
        ps[i] = i / 11.0;   /* 0 .. 1 inclusive, as "from 0 % to 100 %" */
    const double scales[2] = { 1.0, 1.02 };
    for (int sc = 0; sc < 2; sc++) {
        fold_scale = scales[sc];
        write_fe(path, &g, ps, 12, TABLE5, 7, xr_fold);
        gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 11, 4);
        assert_non_null(s);
        size_t sp, sd;
        const double *p, *d, *k;
        gb_mesh_surface_grid(s, &sp, &sd, &p, &d, &k);
        assert_int_equal(sp, 11);
        for (size_t i = 0; i < 11; i++)
            for (size_t j = 0; j < sd; j++) {
                double c = c_wave(p[i]) * (i == 0 ? 0.5 * (1.0 + fold_scale) : 1.0);
                /* the grid i / 11 meets the positions; p[i] = i / 11 may differ from the
                 * file's value by one rounding */
                assert_close(k[i * sd + j], c * (A_b - A_a / d[j]), 0.0, 1e-12);
            }
        gb_mesh_surface_destroy(s);
    }
    /* only p = 1, no p = 0: it becomes p = 0 */
    fold_scale = 1.0;
    double ps2[4] = { 0.25, 0.5, 0.75, 1.0 };
    write_fe(path, &g, ps2, 4, TABLE5, 7, xr_fold);
    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 4, 3);
    assert_non_null(s);
    const double *k, *d;
    size_t sd;
    gb_mesh_surface_grid(s, NULL, &sd, NULL, &d, &k);
    assert_close(k[0], c_wave(0.0) * (A_b - A_a / d[0]), 0.0, 1e-12);
    assert_close(k[1 * sd], c_wave(0.25) * (A_b - A_a / d[0]), 0.0, 1e-12);
    gb_mesh_surface_destroy(s);
    gb_test_rmtree(dir);
    free(dir);
}

/* ---- failures -------------------------------------------------------------------- */

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* A small valid file: 2 positions x 2 torques, displacements from model A. */
static void small_rows(const gb_fe_geometry *g, char *buf, size_t n, int variant)
{
    size_t off = (size_t)snprintf(buf, n, "pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg\n");
    const double ps[2] = { 0.0, 0.5 }, ts[2] = { 2.0, 8.0 };
    for (int i = 0; i < 2; i++)
        for (int t = 0; t < 2; t++) {
            double xr = xr_linear(ps[i], ts[t], g);
            if (variant == 1 && i == 1 && t == 1)
                xr = -xr;                        /* wrong sign */
            if (variant == 2 && i == 1 && t == 1)
                xr = 0.5 * xr_linear(ps[i], ts[0], g);  /* compresses less under more torque */
            if (variant == 3 && i == 1)
                xr *= 100.0;                     /* ranges do not overlap */
            double d[8];
            displacements(g, xr, d);
            off += (size_t)snprintf(buf + off, n - off, "%.17g,%.17g", ps[i], ts[t]);
            for (int q = 0; q < 8; q++)
                off += (size_t)snprintf(buf + off, n - off, ",%.17g", d[q]);
            off += (size_t)snprintf(buf + off, n - off, "\n");
        }
}

static void expect_edata(const char *path, const gb_fe_geometry *g, const char *needle)
{
    gb_error_clear();
    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, g, 8, 4);
    if (s != NULL)
        fail_msg("accepted a file that should fail with '%s'", needle);
    if (gb_error_code() != GB_EDATA)
        fail_msg("code %d for '%s': %s", gb_error_code(), needle, gb_error_message());
    if (strstr(gb_error_message(), needle) == NULL)
        fail_msg("message '%s' lacks '%s'", gb_error_message(), needle);
}

static void bad_files_are_refused(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    gb_fe_geometry g = paper_geometry();
    const char *path = gb_test_path(dir, "bad.csv");
    char buf[8192], text[3 * 8192];

    small_rows(&g, buf, sizeof buf, 0);
    write_text(path, buf);
    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 8, 4);
    assert_non_null(s);   /* the base case is valid */
    gb_mesh_surface_destroy(s);

    write_text(path, "");
    expect_edata(path, &g, "empty file");
    write_text(path, "pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg\n");
    expect_edata(path, &g, "line 1: wrong header");
    write_text(path, "pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg\n");
    expect_edata(path, &g, "no data rows");

    small_rows(&g, buf, sizeof buf, 1);
    write_text(path, buf);
    expect_edata(path, &g, "line 5: x_r = ");
    expect_edata(path, &g, "is not a compression");

    small_rows(&g, buf, sizeof buf, 2);
    write_text(path, buf);
    expect_edata(path, &g, "line 5: torque is not increasing along the compression at pitch_fraction 0.5");

    small_rows(&g, buf, sizeof buf, 3);
    write_text(path, buf);
    expect_edata(path, &g, "compression ranges do not overlap");

    /* field-level problems, on line 3 */
    small_rows(&g, buf, sizeof buf, 0);
    const char *line3 = strchr(strchr(buf, '\n') + 1, '\n') + 1;
    size_t head = (size_t)(line3 - buf);
    const struct { const char *row, *needle; } cases[] = {
        { "0,abc,0,0,0,0,0,0,0,0\n", "line 3: 'abc' is not a number" },
        { "0,2,0,0,nan,0,0,0,0,0\n", "line 3: zw is not finite" },
        { "1.5,2,0,0,0,0,0,0,0,0\n", "line 3: pitch fraction 1.5 is not in [0, 1]" },
        { "0,0,0,0,0,0,0,0,0,0\n", "line 3: worm torque 0 N m is not positive" },
        { "0,-2,0,0,0,0,0,0,0,0\n", "line 3: worm torque -2 N m is not positive" },
        { "0,2,0,0,0,0,0,0,0\n", "line 3: missing value for 'uthg'" },
        { "0,2,0,0,0,0,0,0,0,0,0\n", "line 3: more than 10 fields" },
        { "0,2,0,0,0,0,0,0,0,0\n", "line 3: x_r = 0 m is not a compression" },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        snprintf(text, sizeof text, "%.*s%s%s", (int)head, buf, cases[c].row, line3);
        write_text(path, text);
        expect_edata(path, &g, cases[c].needle);
    }
    /* a duplicate row and a missing one */
    const char *line4 = strchr(line3, '\n') + 1;
    snprintf(text, sizeof text, "%s%.*s", buf, (int)(line4 - line3), line3);
    write_text(path, text);
    expect_edata(path, &g, "line 6: duplicate (pitch_fraction 0, torque_Nm 8), first on line 3");
    snprintf(text, sizeof text, "%.*s%s", (int)head, buf, line4);
    write_text(path, text);
    expect_edata(path, &g, "not a (pitch x torque) grid: no row for pitch_fraction 0 at torque_Nm 8");
    /* one torque only */
    write_text(path, "pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg\n"
                     "0,2,1e-7,0,0,0,0,0,0,0\n0.5,2,1e-7,0,0,0,0,0,0,0\n");
    expect_edata(path, &g, "at least two are needed");

    /* inputs and arguments */
    assert_null(gb_mesh_surface_from_fe(gb_test_path(dir, "missing.csv"), &g, 8, 4));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    small_rows(&g, buf, sizeof buf, 0);
    write_text(path, buf);
    assert_null(gb_mesh_surface_from_fe(path, NULL, 8, 4));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_from_fe(path, &g, 0, 4));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_from_fe(path, &g, 8, 1));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_mesh_surface_from_fe(path, &g, 100001, 4));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_fe_geometry bad = g;
    bad.r_fe_gear_m = 0.0;
    assert_null(gb_mesh_surface_from_fe(path, &bad, 8, 4));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    bad = g;
    bad.pressure_angle_rad = NAN;
    assert_null(gb_mesh_surface_from_fe(path, &bad, 8, 4));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    bad = g;
    bad.lead_angle_rad = M_PI / 2;
    assert_null(gb_mesh_surface_from_fe(path, &bad, 8, 4));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_fe_point *pt = NULL;
    size_t n;
    assert_int_equal(gb_fe_read(path, &g, &pt, NULL, NULL, NULL), GB_EINVAL);
    assert_int_equal(gb_fe_read(path, &g, &pt, &n, NULL, NULL), GB_OK);
    assert_int_equal(n, 4);
    free(pt);
    gb_test_rmtree(dir);
    free(dir);
}

/* Grids that cannot describe the mesh over a pitch: a file cut after its first position
 * or part way through the pitch (each reads as a rectangular grid, and gave a surface
 * flat in pitch or one that stretched a third of a pitch over the whole), positions
 * written twice with different rounding, and lines no FE file has. */
static void degenerate_grids_are_refused(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    gb_fe_geometry g = paper_geometry();
    const char *path = gb_test_path(dir, "cut.csv");
    double ps[12];
    for (int i = 0; i < 12; i++)
        ps[i] = i / 12.0;
    write_fe(path, &g, ps, 12, TABLE5, 7, xr_wave);
    gb_mesh_surface *s = gb_mesh_surface_from_fe(path, &g, 24, 5);
    assert_non_null(s);   /* the whole pitch */
    gb_mesh_surface_destroy(s);

    write_fe(path, &g, ps, 1, TABLE5, 7, xr_wave);
    expect_edata(path, &g, "1 pitch position (p = 0): at least 2 are needed to describe the mesh over a pitch");
    write_fe(path, &g, ps, 6, TABLE5, 7, xr_wave);
    expect_edata(path, &g, "the pitch positions stop at p = 0.416667: the gap to the next pitch "
                           "(p = 0 + 1) is 0.583 of the pitch, 7.0 times the largest gap between "
                           "positions (0.0833); the grid does not cover a pitch");
    write_fe(path, &g, ps, 11, TABLE5, 7, xr_wave);
    expect_edata(path, &g, "the pitch positions stop at p = 0.833333");
    gb_fe_point *pt = NULL;
    size_t n;
    assert_int_equal(gb_fe_read(path, &g, &pt, &n, NULL, NULL), GB_EDATA);   /* the reader too */
    /* p = 1 is p = 0: {0.5, 1} is {0, 0.5}, a whole pitch; {1} alone is one position */
    const double half[2] = { 0.5, 1.0 }, one[1] = { 1.0 };
    write_fe(path, &g, half, 2, TABLE5, 7, xr_wave);
    s = gb_mesh_surface_from_fe(path, &g, 8, 4);
    assert_non_null(s);
    gb_mesh_surface_destroy(s);
    write_fe(path, &g, one, 1, TABLE5, 7, xr_wave);
    expect_edata(path, &g, "1 pitch position (p = 1; p = 1 is p = 0)");
    /* the same position written twice with different rounding */
    const double twice[4] = { 0.0, 0.25, 0.25 + 1e-9, 0.5 };
    write_fe(path, &g, twice, 4, TABLE5, 7, xr_wave);
    expect_edata(path, &g, "pitch positions 0.25 and 0.25000000100000003 are 1e-09 of a pitch apart");
    /* a line longer than any FE row (65536 bytes), generated: refused, not grown */
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg\n0", f);
    for (int i = 0; i < 70000; i++)
        fputc('0', f);
    fputs(",2,0,0,0,0,0,0,0,0\n", f);
    fclose(f);
    expect_edata(path, &g, "line 2: longer than 65536 bytes (not a mesh stiffness file?)");
    gb_test_rmtree(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(compression_is_eq20),
        cmocka_unit_test(exact_where_the_interpolation_is),
        cmocka_unit_test(hertzian_within_the_interpolation_bound),
        cmocka_unit_test(converges_between_positions),
        cmocka_unit_test(position_one_is_position_zero),
        cmocka_unit_test(bad_files_are_refused),
        cmocka_unit_test(degenerate_grids_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
