/* Mesh stiffness from averaged FE displacements (paper section 3, Eqs. 19-21;
 * docs/mesh.md): x_r per (pitch, torque) by Eq. 20 with
 * theta = u_theta / r_FE (Eq. 21), k_m = T / (R_w x_r) (Eq. 19), then the surface
 * k_m(p, delta) resampled on a rectangular grid (paper Fig. 12): monotone in delta
 * per pitch position, periodic in p, with the interpolation of mesh_surface.c. */
#include "gearbench/mesh.h"

#include "gearbench/error.h"
#include "model/mesh_csv.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const char *const fe_cols[] = { "pitch_fraction", "torque_Nm", "xw", "yw", "zw", "uthw",
                                       "xg", "yg", "zg", "uthg" };
enum { FE_NCOL = 10, MAX_POINTS = 100000 };

typedef gb_fe_point fe_row;

static int cmp_fe(const void *a, const void *b)
{
    const fe_row *x = a, *y = b;
    if (x->pitch_fraction != y->pitch_fraction)
        return x->pitch_fraction < y->pitch_fraction ? -1 : 1;
    if (x->torque_Nm != y->torque_Nm)
        return x->torque_Nm < y->torque_Nm ? -1 : 1;
    return x->line < y->line ? -1 : (x->line > y->line);
}

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y);
}

static int check_geometry(const gb_fe_geometry *g, size_t n_pitch, size_t n_delta)
{
    if (g == NULL)
        return gb_error_set(GB_EINVAL, "mesh stiffness from FE: no geometry");
    if (!(g->pressure_angle_rad > 0.0 && g->pressure_angle_rad < M_PI / 2))
        return gb_error_set(GB_EINVAL, "pressure angle %g rad is not in (0, pi/2)", g->pressure_angle_rad);
    if (!(g->lead_angle_rad > 0.0 && g->lead_angle_rad < M_PI / 2))
        return gb_error_set(GB_EINVAL, "lead angle %g rad is not in (0, pi/2)", g->lead_angle_rad);
    const double *r[4] = { &g->worm_radius_m, &g->gear_radius_m, &g->r_fe_worm_m, &g->r_fe_gear_m };
    const char *names[4] = { "worm radius", "gear radius", "FE node radius of the worm",
                             "FE node radius of the gear" };
    for (int i = 0; i < 4; i++)
        if (!(*r[i] > 0.0 && isfinite(*r[i])))
            return gb_error_set(GB_EINVAL, "%s %g m is not positive", names[i], *r[i]);
    if (n_pitch < 1 || n_pitch > MAX_POINTS)
        return gb_error_set(GB_EINVAL, "pitch points %zu is not in [1, %d]", n_pitch, MAX_POINTS);
    if (n_delta < 2 || n_delta > MAX_POINTS)
        return gb_error_set(GB_EINVAL, "delta points %zu is not in [2, %d]", n_delta, MAX_POINTS);
    if (n_pitch * n_delta > 10 * (size_t)MAX_POINTS)
        return gb_error_set(GB_EINVAL, "surface grid %zu x %zu is larger than %d points", n_pitch,
                            n_delta, 10 * MAX_POINTS);
    return GB_OK;
}

double gb_fe_compression(const gb_fe_geometry *g, const double d[8])
{
    double c1 = cos(g->pressure_angle_rad) * sin(g->lead_angle_rad);
    double c2 = cos(g->pressure_angle_rad) * cos(g->lead_angle_rad);
    double c3 = sin(g->pressure_angle_rad);
    double th_w = d[3] / g->r_fe_worm_m, th_g = d[7] / g->r_fe_gear_m;       /* Eq. 21 */
    return c1 * (d[0] - d[4] - g->worm_radius_m * th_w)                      /* Eq. 20 */
         + c2 * (-d[1] + d[5] - g->gear_radius_m * th_g)
         + c3 * (d[2] - d[6]);
}

/* Read, reduce (Eqs. 19-21) and check the grid. On success rows[n] are sorted by
 * (pitch, torque), with np positions and nt torques. */
static int read_fe(const char *path, const gb_fe_geometry *g, fe_row **rows_out, size_t *n_out,
                   size_t *np_out, size_t *nt_out)
{
    if (g == NULL)
        return gb_error_set(GB_EINVAL, "mesh stiffness from FE: no geometry");
    gb_mesh_csv r;
    fe_row *rows = NULL;
    double *ts = NULL;
    size_t n = 0, cap = 0;
    int rc = gb_mesh_csv_open(&r, path);
    if (rc != GB_OK)
        return rc;
    int got = gb_mesh_csv_next(&r);
    if (got < 0) {
        rc = got;
        goto done;
    }
    if (got == 0) {
        rc = gb_error_set(GB_EDATA, "'%s': empty file (expected the header "
                          "'pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg')", path);
        goto done;
    }
    if ((rc = gb_mesh_csv_header(&r, fe_cols, FE_NCOL)) != GB_OK)
        goto done;
    while ((got = gb_mesh_csv_next(&r)) == 1) {
        double v[FE_NCOL];
        if ((rc = gb_mesh_csv_numbers(&r, fe_cols, v, FE_NCOL)) != GB_OK)
            goto done;
        if (!(v[0] >= 0.0 && v[0] <= 1.0)) {
            rc = gb_error_set(GB_EDATA, "'%s' line %zu: pitch fraction %.17g is not in [0, 1]",
                              path, r.lineno, v[0]);
            goto done;
        }
        if (!(v[1] > 0.0)) {
            rc = gb_error_set(GB_EDATA, "'%s' line %zu: worm torque %.17g N m is not positive",
                              path, r.lineno, v[1]);
            goto done;
        }
        double xr = gb_fe_compression(g, v + 2);
        if (!(xr > 0.0) || !isfinite(xr)) {
            rc = gb_error_set(GB_EDATA, "'%s' line %zu: x_r = %.6g m is not a compression "
                              "(Eq. 20 must be > 0 under a positive worm torque: check the signs of "
                              "uthw and uthg)", path, r.lineno, xr);
            goto done;
        }
        double k = v[1] / (g->worm_radius_m * xr);                         /* Eq. 19 */
        if (!isfinite(k)) {
            rc = gb_error_set(GB_EDATA, "'%s' line %zu: stiffness T / (R_w x_r) is not finite",
                              path, r.lineno);
            goto done;
        }
        if (n == GB_MESH_CSV_ROWS_MAX) {
            rc = gb_error_set(GB_EDATA, "'%s' line %zu: more than %d data rows (not an FE result "
                              "of one pitch?)", path, r.lineno, GB_MESH_CSV_ROWS_MAX);
            goto done;
        }
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 128;
            fe_row *nr = nc > SIZE_MAX / sizeof *rows ? NULL : realloc(rows, nc * sizeof *rows);
            if (nr == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
                goto done;
            }
            rows = nr;
            cap = nc;
        }
        rows[n++] = (fe_row){ .pitch_fraction = v[0], .torque_Nm = v[1], .x_r_m = xr,
                              .k_N_per_m = k, .line = r.lineno };
    }
    if (got < 0) {
        rc = got;
        goto done;
    }
    if (n == 0) {
        rc = gb_error_set(GB_EDATA, "'%s': no data rows after the header", path);
        goto done;
    }
    qsort(rows, n, sizeof *rows, cmp_fe);
    for (size_t i = 1; i < n; i++)
        if (rows[i].pitch_fraction == rows[i - 1].pitch_fraction && rows[i].torque_Nm == rows[i - 1].torque_Nm) {
            rc = gb_error_set(GB_EDATA, "'%s' line %zu: duplicate (pitch_fraction %.17g, torque_Nm "
                              "%.17g), first on line %zu", path, rows[i].line, rows[i].pitch_fraction, rows[i].torque_Nm,
                              rows[i - 1].line);
            goto done;
        }
    ts = malloc(n * sizeof *ts);
    if (ts == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        ts[i] = rows[i].torque_Nm;
    qsort(ts, n, sizeof *ts, cmp_dbl);
    size_t nt = 0, np = 0;
    for (size_t i = 0; i < n; i++)
        if (i == 0 || ts[i] != ts[nt - 1])
            ts[nt++] = ts[i];
    /* a (pitch x torque) grid: every position holds every torque once */
    for (size_t at = 0; at < n; np++) {
        double p = rows[at].pitch_fraction;
        for (size_t t = 0; t < nt; t++, at++)
            if (at >= n || rows[at].pitch_fraction != p || rows[at].torque_Nm != ts[t]) {
                rc = gb_error_set(GB_EDATA, "'%s': not a (pitch x torque) grid: no row for "
                                  "pitch_fraction %.17g at torque_Nm %.17g", path, p, ts[t]);
                goto done;
            }
    }
    if (nt < 2) {
        rc = gb_error_set(GB_EDATA, "'%s': one torque per pitch position; at least two are needed "
                          "to relate the stiffness to the compression", path);
        goto done;
    }
    /* the positions must cover a pitch: a file cut after a position reads as a grid */
    for (size_t i = 0; i < np; i++)
        ts[i] = rows[i * nt].pitch_fraction;   /* ts is free again: np <= n */
    if ((rc = gb_mesh_check_pitch_cover(path, ts, np)) != GB_OK)
        goto done;
    for (size_t i = 0; i < np; i++)
        for (size_t t = 1; t < nt; t++) {
            const fe_row *a = &rows[i * nt + t - 1], *b = &rows[i * nt + t];
            if (!(b->x_r_m > a->x_r_m)) {
                rc = gb_error_set(GB_EDATA, "'%s' line %zu: torque is not increasing along the "
                                  "compression at pitch_fraction %.17g: x_r = %.6g m at %g N m, but "
                                  "%.6g m at %g N m (line %zu)", path, b->line, b->pitch_fraction, b->x_r_m, b->torque_Nm,
                                  a->x_r_m, a->torque_Nm, a->line);
                goto done;
            }
        }
    *rows_out = rows;
    *n_out = n;
    *np_out = np;
    *nt_out = nt;
    rows = NULL;
    rc = GB_OK;
done:
    gb_mesh_csv_close(&r);
    free(rows);
    free(ts);
    return rc;
}

int gb_fe_read(const char *csv_path, const gb_fe_geometry *g, gb_fe_point **points,
               size_t *n, size_t *n_pitch, size_t *n_torque)
{
    if (check_geometry(g, 1, 2) != GB_OK)
        return gb_error_code();
    if (points == NULL || n == NULL)
        return gb_error_set(GB_EINVAL, "gb_fe_read: NULL output");
    size_t np, nt;
    int rc = read_fe(csv_path, g, points, n, &np, &nt);
    if (rc == GB_OK) {
        if (n_pitch) *n_pitch = np;
        if (n_torque) *n_torque = nt;
    }
    return rc;
}

gb_mesh_surface *gb_mesh_surface_from_fe(const char *csv_path, const gb_fe_geometry *g,
                                         size_t n_pitch, size_t n_delta)
{
    if (check_geometry(g, n_pitch, n_delta) != GB_OK)
        return NULL;
    fe_row *rows = NULL;
    size_t n, np, nt;
    if (read_fe(csv_path, g, &rows, &n, &np, &nt) != GB_OK)
        return NULL;
    gb_mesh_surface *out = NULL, *mid = NULL;
    double *pos = malloc(np * sizeof *pos), *dg = malloc(n_delta * sizeof *dg);
    double *kpos = malloc(np * n_delta * sizeof *kpos), *xr = malloc(nt * sizeof *xr);
    double *tq = malloc(nt * sizeof *tq), *pout = malloc(n_pitch * sizeof *pout);
    double *kout = malloc(n_pitch * n_delta * sizeof *kout);
    if (!pos || !dg || !kpos || !xr || !tq || !pout || !kout) {
        gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    /* the compressions every position covers: no extrapolation anywhere */
    double lo = 0.0, hi = INFINITY;
    for (size_t i = 0; i < np; i++) {
        lo = fmax(lo, rows[i * nt].x_r_m);
        hi = fmin(hi, rows[i * nt + nt - 1].x_r_m);
    }
    if (!(lo < hi)) {
        gb_error_set(GB_EDATA, "'%s': the pitch positions' compression ranges do not overlap "
                     "(largest smallest x_r %.6g m >= smallest largest x_r %.6g m)", csv_path, lo, hi);
        goto done;
    }
    /* log-spaced: a Hertzian contact changes fastest at small compressions */
    for (size_t j = 0; j < n_delta; j++)
        dg[j] = lo * pow(hi / lo, (double)j / (double)(n_delta - 1));
    dg[0] = lo;
    dg[n_delta - 1] = hi;
    for (size_t j = 1; j < n_delta; j++)
        if (!(dg[j] > dg[j - 1])) {
            gb_error_set(GB_EDATA, "'%s': the common compression range [%.6g, %.6g] m is too narrow "
                         "for %zu points", csv_path, lo, hi, n_delta);
            goto done;
        }
    /* per position: the torque as a monotone function of the compression (Steffen),
     * then k = T / (R_w delta): the secant of Eq. 19, exact at the FE points */
    for (size_t i = 0; i < np; i++) {
        pos[i] = rows[i * nt].pitch_fraction;
        for (size_t t = 0; t < nt; t++) {
            xr[t] = rows[i * nt + t].x_r_m;
            tq[t] = rows[i * nt + t].torque_Nm;
        }
        const double zero = 0.0;
        gb_mesh_surface *curve = gb_mesh_surface_create(&zero, 1, xr, nt, tq);
        if (curve == NULL) {
            gb_error_prefix("'%s': ", csv_path);
            goto done;
        }
        for (size_t j = 0; j < n_delta; j++)
            kpos[i * n_delta + j] = gb_mesh_surface_eval(curve, 0.0, dg[j], NULL, NULL) /
                                    (g->worm_radius_m * dg[j]);
        gb_mesh_surface_destroy(curve);
    }
    /* p = 1 is p = 0 one pitch later: fold it, averaging when both were simulated */
    size_t npos = np;
    if (pos[np - 1] == 1.0) {
        if (pos[0] == 0.0 && np > 1) {
            for (size_t j = 0; j < n_delta; j++)
                kpos[j] = 0.5 * (kpos[j] + kpos[(np - 1) * n_delta + j]);
            npos = np - 1;
        } else {
            for (size_t j = 0; j < n_delta; j++) {
                double last = kpos[(np - 1) * n_delta + j];
                for (size_t i = np - 1; i > 0; i--)
                    kpos[i * n_delta + j] = kpos[(i - 1) * n_delta + j];
                kpos[j] = last;
            }
            memmove(pos + 1, pos, (np - 1) * sizeof *pos);
            pos[0] = 0.0;
        }
    }
    mid = gb_mesh_surface_create(pos, npos, dg, n_delta, kpos);
    if (mid == NULL) {
        gb_error_prefix("'%s': ", csv_path);
        goto done;
    }
    /* periodic in p onto the uniform output grid (exact where it meets a position) */
    for (size_t m = 0; m < n_pitch; m++) {
        pout[m] = (double)m / (double)n_pitch;
        for (size_t j = 0; j < n_delta; j++)
            kout[m * n_delta + j] = gb_mesh_surface_eval(mid, pout[m], dg[j], NULL, NULL);
    }
    out = gb_mesh_surface_create(pout, n_pitch, dg, n_delta, kout);
    if (out == NULL)
        gb_error_prefix("'%s': ", csv_path);
done:
    free(rows); free(pos); free(dg); free(kpos); free(xr); free(tq); free(pout); free(kout);
    gb_mesh_surface_destroy(mid);
    return out;
}
