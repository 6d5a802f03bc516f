/* The mesh stiffness surface k_m(p, delta) of docs/model.md (paper Eq. 7, Fig. 12):
 * a C1 bicubic Hermite surface, periodic in the pitch fraction p, clamped in the
 * compression delta, zero for delta <= 0, with Steffen (monotone, no overshoot)
 * nodal slopes; coefficients are precomputed so that evaluation is a table lookup
 * and 16 multiply-adds. Also the long-form surface CSV reader/writer. */
#include "gearbench/mesh.h"

#include "gearbench/error.h"
#include "gearbench/output.h"
#include "model/mesh_csv.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* One axis of the grid with a uniform bucket table, so that locating a cell costs
 * one multiply and (almost always) no loop iteration, also on uneven grids. */
typedef struct axis {
    size_t n;          /* nodes */
    size_t ncell;      /* cells: n for the periodic axis, max(n - 1, 1) otherwise */
    double *x;         /* n + 1 node positions (periodic: x[n] = x[0] + 1) */
    double *inv_h;     /* 1 / cell width, ncell values (1 for a degenerate axis) */
    uint32_t *bucket;  /* nbucket first-cell indices */
    size_t nbucket;
    double lo, scale;  /* bucket = (x - lo) * scale */
    int single;        /* buckets narrower than every cell: one step at most */
} axis;

struct gb_mesh_surface {
    axis ap, ad;
    double *k;         /* np * nd node values, copied */
    double *coef;      /* ap.ncell * ad.ncell * CELL doubles: 16 bicubic coefficients
                          a[4 j + i] of u^i v^j (the four u-rows evaluate side by
                          side), then 12 of d/ddelta, b[4 j + i] of u^i v^j, already
                          divided by the cell width */
};

enum { MAX_BUCKETS = 1 << 16, CELL = 28 };

static int axis_init(axis *a, const double *x, size_t n, int periodic)
{
    a->n = n;
    a->ncell = periodic ? n : (n > 1 ? n - 1 : 1);
    a->x = malloc((n + 1) * sizeof *a->x);
    a->inv_h = malloc(a->ncell * sizeof *a->inv_h);
    if (a->x == NULL || a->inv_h == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    memcpy(a->x, x, n * sizeof *x);
    a->x[n] = periodic ? x[0] + 1.0 : x[n - 1];
    double span = periodic ? 1.0 : x[n - 1] - x[0];
    double hmin = span;
    for (size_t c = 0; c < a->ncell; c++) {
        double h = (periodic || n > 1) ? a->x[c + 1] - a->x[c] : 1.0;
        if (!(h > 0.0))
            return gb_error_set(GB_EINVAL, "grid cell %zu has zero width", c);
        a->inv_h[c] = 1.0 / h;
        if (h < hmin)
            hmin = h;
    }
    size_t nb = 4 * a->ncell;
    if (span > 0.0 && span / hmin > (double)nb)
        nb = span / hmin > (double)MAX_BUCKETS ? MAX_BUCKETS : (size_t)(span / hmin) + 1;
    if (nb > MAX_BUCKETS)
        nb = MAX_BUCKETS;
    a->nbucket = nb;
    a->single = span > 0.0 && span / (double)nb < hmin * (1.0 - 1e-9);
    a->bucket = malloc((nb + 1) * sizeof *a->bucket);   /* + 1: x at the very top */
    if (a->bucket == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    a->lo = x[0];
    a->scale = span > 0.0 ? (double)nb / span : 0.0;
    size_t c = 0;
    for (size_t b = 0; b < nb; b++) {
        double xb = a->scale > 0.0 ? a->lo + (double)b / a->scale : a->lo;
        while (c + 1 < a->ncell && a->x[c + 1] <= xb)
            c++;
        a->bucket[b] = (uint32_t)c;
    }
    a->bucket[nb] = (uint32_t)(a->ncell - 1);
    return GB_OK;
}

static void axis_free(axis *a)
{
    free(a->x);
    free(a->inv_h);
    free(a->bucket);
}

/* The cell holding x and the local coordinate in [0, 1]. x must lie in
 * [x[0], x[ncell]] (the callers clamp or wrap it first), so fb is in [0, nbucket].
 * Branch-free but for the walk on grids too uneven for the bucket table. */
static inline size_t axis_locate(const axis *a, double x, double *t)
{
    double fb = (x - a->lo) * a->scale;
    long b = (long)fb;   /* a signed conversion is one instruction */
    b = b < (long)a->nbucket ? b : (long)a->nbucket;
    size_t c = a->bucket[b];
    if (a->single) {
        /* a bucket holds at most one node: one step forward, or one back when fb
         * rounded up into the next bucket (x has n + 1 entries: x[c + 1] exists;
         * x >= x[0], so no step back from cell 0) */
        c += (size_t)(a->x[c + 1] <= x);
        c = c < a->ncell ? c : a->ncell - 1;
        c -= (size_t)(x < a->x[c]);
    } else {
        while (c + 1 < a->ncell && a->x[c + 1] <= x)
            c++;
        while (c > 0 && x < a->x[c])
            c--;
    }
    double u = (x - a->x[c]) * a->inv_h[c];
    u = u < 0.0 ? 0.0 : u;
    *t = u > 1.0 ? 1.0 : u;
    return c;
}

/* The u^i row of a cell's coefficients at v: the same expression at create time
 * (node exactness) and in eval. */
static inline double row_value(const double *a, int i, double v, double v2, double v3)
{
    return (a[i] + a[4 + i] * v) + (a[8 + i] * v2 + a[12 + i] * v3);
}

/* Steffen (1990) slope at a node from the neighbouring widths and secants: monotone
 * data stay monotone, and the curve never overshoots its nodes. */
static double steffen(double h0, double s0, double h1, double s1)
{
    double pm = (s0 * h1 + s1 * h0) / (h0 + h1);
    if (s0 * s1 <= 0.0)
        return 0.0;
    double m = fmin(fabs(s0), fabs(s1));
    m = fmin(m, 0.5 * fabs(pm));
    return copysign(2.0 * m, s0);
}

/* Steffen's one-sided end slope: the end derivative of the parabola through the first
 * three nodes, limited to the same sign as and at most twice the first secant. */
static double steffen_end(double h0, double s0, double h1, double s1)
{
    double pe = s0 * (1.0 + h0 / (h0 + h1)) - s1 * h0 / (h0 + h1);
    if (pe * s0 <= 0.0)
        return 0.0;
    if (fabs(pe) > 2.0 * fabs(s0))
        return 2.0 * s0;
    return pe;
}

/* Slopes of f (stride `stride`) on an axis: periodic (period 1) or not. */
static void slopes(const double *x, size_t n, int periodic, const double *f, size_t stride,
                   double *out, size_t ostride)
{
    if (n == 1) {
        out[0] = 0.0;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        double fi = f[i * stride];
        if (periodic) {
            size_t im = i == 0 ? n - 1 : i - 1, ip = i + 1 == n ? 0 : i + 1;
            double xm = i == 0 ? x[n - 1] - 1.0 : x[im];
            double xp = i + 1 == n ? x[0] + 1.0 : x[ip];
            double h0 = x[i] - xm, h1 = xp - x[i];
            out[i * ostride] = steffen(h0, (fi - f[im * stride]) / h0, h1, (f[ip * stride] - fi) / h1);
        } else if (n == 2) {
            out[i * ostride] = (f[stride] - f[0]) / (x[1] - x[0]);
        } else if (i == 0 || i + 1 == n) {
            size_t a = i == 0 ? 0 : n - 1, b = i == 0 ? 1 : n - 2, c = i == 0 ? 2 : n - 3;
            /* widths counted away from the end; secants do not depend on the direction */
            double h0 = fabs(x[b] - x[a]), h1 = fabs(x[c] - x[b]);
            double s0 = (f[b * stride] - f[a * stride]) / (x[b] - x[a]);
            double s1 = (f[c * stride] - f[b * stride]) / (x[c] - x[b]);
            out[i * ostride] = steffen_end(h0, s0, h1, s1);
        } else {
            double h0 = x[i] - x[i - 1], h1 = x[i + 1] - x[i];
            out[i * ostride] = steffen(h0, (fi - f[(i - 1) * stride]) / h0, h1,
                                       (f[(i + 1) * stride] - fi) / h1);
        }
    }
}

/* 1-D cubic Hermite on [0, 1] from values and scaled slopes: c[0..3] of u^0..u^3. */
static void hermite(double f0, double f1, double d0, double d1, double c[4])
{
    c[0] = f0;
    c[1] = d0;
    c[2] = -3.0 * f0 + 3.0 * f1 - 2.0 * d0 - d1;
    c[3] = 2.0 * f0 - 2.0 * f1 + d0 + d1;
}

static int check_grid(const double *p, size_t np, const double *delta, size_t nd, const double *k)
{
    if (p == NULL || delta == NULL || k == NULL)
        return gb_error_set(GB_EINVAL, "mesh surface: NULL grid array");
    if (np == 0 || nd == 0)
        return gb_error_set(GB_EINVAL, "mesh surface: empty grid (%zu x %zu)", np, nd);
    if (np > UINT32_MAX / 2 || nd > UINT32_MAX / 2 || np > SIZE_MAX / 16 / nd / sizeof(double))
        return gb_error_set(GB_ENOMEM, "mesh surface: grid %zu x %zu is too large", np, nd);
    for (size_t i = 0; i < np; i++) {
        if (!(p[i] >= 0.0 && p[i] < 1.0))
            return gb_error_set(GB_EINVAL, "mesh surface: pitch fraction %.17g is not in [0, 1)", p[i]);
        if (i > 0 && !(p[i] > p[i - 1]))
            return gb_error_set(GB_EINVAL, "mesh surface: pitch fractions are not increasing at %zu", i);
    }
    for (size_t j = 0; j < nd; j++) {
        if (!(delta[j] > 0.0 && isfinite(delta[j])))
            return gb_error_set(GB_EINVAL, "mesh surface: compression %.17g m is not positive", delta[j]);
        if (j > 0 && !(delta[j] > delta[j - 1]))
            return gb_error_set(GB_EINVAL, "mesh surface: compressions are not increasing at %zu", j);
    }
    for (size_t i = 0; i < np * nd; i++)
        if (!(k[i] > 0.0 && isfinite(k[i])))
            return gb_error_set(GB_EINVAL, "mesh surface: stiffness %.17g N/m at (%zu, %zu) is not positive and finite",
                                k[i], i / nd, i % nd);
    return GB_OK;
}

static int check_positive(const gb_mesh_surface *s);

gb_mesh_surface *gb_mesh_surface_create(const double *p, size_t np, const double *delta,
                                        size_t nd, const double *k)
{
    if (check_grid(p, np, delta, nd, k) != GB_OK)
        return NULL;
    gb_mesh_surface *s = calloc(1, sizeof *s);
    double *fp = NULL, *fd = NULL, *fpd = NULL, *tmp = NULL;
    if (s == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    if (axis_init(&s->ap, p, np, 1) != GB_OK || axis_init(&s->ad, delta, nd, 0) != GB_OK)
        goto fail;
    size_t nn = np * nd, ncp = s->ap.ncell, ncd = s->ad.ncell;
    s->k = malloc(nn * sizeof *s->k);
    s->coef = malloc(ncp * ncd * CELL * sizeof *s->coef);
    fp = malloc(nn * sizeof *fp);
    fd = malloc(nn * sizeof *fd);
    fpd = malloc(nn * sizeof *fpd);
    tmp = malloc(nn * sizeof *tmp);
    if (s->k == NULL || s->coef == NULL || !fp || !fd || !fpd || !tmp) {
        gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    memcpy(s->k, k, nn * sizeof *k);

    /* nodal derivatives: dk/dp (periodic), dk/ddelta, and the twist d2k/dp ddelta
     * as the mean of the two orders of differentiation */
    for (size_t j = 0; j < nd; j++)
        slopes(p, np, 1, k + j, nd, fp + j, nd);
    for (size_t i = 0; i < np; i++)
        slopes(delta, nd, 0, k + i * nd, 1, fd + i * nd, 1);
    for (size_t j = 0; j < nd; j++)
        slopes(p, np, 1, fd + j, nd, fpd + j, nd);
    for (size_t i = 0; i < np; i++)
        slopes(delta, nd, 0, fp + i * nd, 1, tmp + i * nd, 1);
    for (size_t n = 0; n < nn; n++)
        fpd[n] = 0.5 * (fpd[n] + tmp[n]);

    for (size_t ci = 0; ci < ncp; ci++) {
        size_t i0 = ci, i1 = ci + 1 == np ? 0 : ci + 1;
        double hp = 1.0 / s->ap.inv_h[ci];
        for (size_t cj = 0; cj < ncd; cj++) {
            size_t j0 = cj, j1 = nd > 1 ? cj + 1 : cj;
            double hd = nd > 1 ? 1.0 / s->ad.inv_h[cj] : 0.0;
#define N(i, j) ((i) * nd + (j))
            /* F = [[f00 f01 fv00 fv01] [f10 f11 fv10 fv11] [fu00 fu01 fuv00 fuv01] [fu10 ...]] */
            double F[4][4] = {
                { k[N(i0, j0)], k[N(i0, j1)], fd[N(i0, j0)] * hd, fd[N(i0, j1)] * hd },
                { k[N(i1, j0)], k[N(i1, j1)], fd[N(i1, j0)] * hd, fd[N(i1, j1)] * hd },
                { fp[N(i0, j0)] * hp, fp[N(i0, j1)] * hp, fpd[N(i0, j0)] * hp * hd, fpd[N(i0, j1)] * hp * hd },
                { fp[N(i1, j0)] * hp, fp[N(i1, j1)] * hp, fpd[N(i1, j0)] * hp * hd, fpd[N(i1, j1)] * hp * hd },
            };
#undef N
            double G[4][4], *a = s->coef + (ci * ncd + cj) * CELL;
            for (int col = 0; col < 4; col++) {
                double c[4];
                hermite(F[0][col], F[1][col], F[2][col], F[3][col], c);
                for (int r = 0; r < 4; r++)
                    G[r][col] = c[r];
            }
            for (int r = 0; r < 4; r++) {
                double c[4];
                hermite(G[r][0], G[r][1], G[r][2], G[r][3], c);
                for (int q = 0; q < 4; q++)
                    a[4 * q + r] = c[q];
            }
            if (nd > 1 && cj + 1 == ncd) {
                /* delta = delta_max is evaluated at v = h * (1 / h), which need not
                 * round to 1, and the four terms need not add up exactly: nudge the
                 * cubic coefficient of the u^0 row until the node value comes out
                 * bit for bit (a change of a few ulps, invisible to C1). */
                double vt = (delta[nd - 1] - delta[nd - 2]) * s->ad.inv_h[cj];
                vt = vt > 1.0 ? 1.0 : vt;
                double target = F[0][1], vt2 = vt * vt, vt3 = vt2 * vt;
                for (int it = 0; it < 16; it++) {
                    double got = row_value(a, 0, vt, vt2, vt3);
                    if (got == target)
                        break;
                    double step = (target - got) / vt3;
                    if (step == 0.0)
                        step = copysign(nextafter(fabs(a[12]), INFINITY) - fabs(a[12]), target - got);
                    a[12] += step;
                }
            }
            double idd = nd > 1 ? s->ad.inv_h[cj] : 0.0;
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < 3; j++)
                    a[16 + 4 * j + i] = (double)(j + 1) * a[4 * (j + 1) + i] * idd;
        }
    }
    free(fp); free(fd); free(fpd); free(tmp);
    if (check_positive(s) != GB_OK) {
        gb_mesh_surface_destroy(s);
        return NULL;
    }
    return s;
fail:
    free(fp); free(fd); free(fpd); free(tmp);
    gb_mesh_surface_destroy(s);
    return NULL;
}

gb_mesh_surface *gb_mesh_surface_constant(double k)
{
    if (!(k > 0.0 && isfinite(k))) {
        gb_error_set(GB_EINVAL, "mesh stiffness %g N/m is not positive and finite", k);
        return NULL;
    }
    const double p = 0.0, delta = GB_MESH_CONSTANT_DELTA_M;
    return gb_mesh_surface_create(&p, 1, &delta, 1, &k);
}

void gb_mesh_surface_destroy(gb_mesh_surface *s)
{
    if (s == NULL)
        return;
    axis_free(&s->ap);
    axis_free(&s->ad);
    free(s->k);
    free(s->coef);
    free(s);
}

double gb_mesh_surface_eval(const gb_mesh_surface *s, double p, double delta,
                            double *dk_dp, double *dk_ddelta)
{
    double pw;
    if (delta > 0.0 && fabs(p) < 4e15) {
        /* frac(p) without a libm call: exact, |p| < 2^52 converts exactly */
        pw = p - (double)(long long)p;
        pw += pw < 0.0 ? 1.0 : 0.0;
    } else if (delta > 0.0 && isfinite(p)) {
        pw = p - floor(p);
    } else {
        /* contact loss; NaN in gives NaN out rather than an arbitrary cell */
        double r = (isnan(delta) || !isfinite(p)) ? NAN : 0.0;
        if (dk_dp) *dk_dp = r;
        if (dk_ddelta) *dk_ddelta = r;
        return r;
    }
    const axis *ap = &s->ap, *ad = &s->ad;
    pw += pw < ap->x[0] ? 1.0 : 0.0;
    double u, v;
    size_t ci = axis_locate(ap, pw, &u);
    /* clamp delta into the grid; outside it the surface is flat in delta */
    double dlo = ad->x[0], dhi = ad->x[ad->n - 1];
    double dc = delta < dlo ? dlo : delta;
    dc = dc > dhi ? dhi : dc;
    size_t cj = axis_locate(ad, dc, &v);
    const double *a = s->coef + (ci * ad->ncell + cj) * CELL;
    double v2 = v * v, v3 = v2 * v;
    double r[4];
    for (int i = 0; i < 4; i++)
        r[i] = row_value(a, i, v, v2, v3);
    double k = ((r[3] * u + r[2]) * u + r[1]) * u + r[0];
    /* derivatives into locals first: a store through dk_dp could alias the
     * coefficients as far as the compiler knows */
    double gp = 0.0, gd = 0.0;
    if (dk_dp)
        gp = ((3.0 * r[3] * u + 2.0 * r[2]) * u + r[1]) * ap->inv_h[ci];
    if (dk_ddelta) {
        const double *b = a + 16;
        double dr[4];
        for (int i = 0; i < 4; i++)
            dr[i] = b[i] + (b[4 + i] * v + b[8 + i] * v2);
        gd = ((dr[3] * u + dr[2]) * u + dr[1]) * u + dr[0];
        if (delta != dc)
            gd = 0.0;   /* clamped: flat in delta */
    }
    if (dk_dp) *dk_dp = gp;
    if (dk_ddelta) *dk_ddelta = gd;
    return k;
}

/* The interpolant stays positive and finite between the nodes (docs/mesh.md): the
 * bicubic's cross terms can overshoot where the table jumps by orders of magnitude
 * between neighbouring nodes (a fuzzed file with one 3.8e61 N/m entry among 1e8 went to
 * -1e40 N/m beside it), which the model would take as a negative mesh stiffness. Each
 * cell is looked at on a 9 x 9 grid of its points, and the surface is refused there. */
static int check_positive(const gb_mesh_surface *s)
{
    const axis *ap = &s->ap, *ad = &s->ad;
    for (size_t ci = 0; ci < ap->ncell; ci++) {
        const double p0 = ap->x[ci], p1 = ci + 1 < ap->n ? ap->x[ci + 1] : ap->x[0] + 1.0;
        for (size_t cj = 0; cj < (ad->n > 1 ? ad->ncell : 1); cj++) {
            const double d0 = ad->x[cj], d1 = ad->n > 1 ? ad->x[cj + 1] : ad->x[0];
            for (int a = 0; a <= 8; a++)
                for (int b = 0; b <= 8; b++) {
                    const double p = p0 + (p1 - p0) * a / 8.0, d = d0 + (d1 - d0) * b / 8.0;
                    double dp, dd, k = gb_mesh_surface_eval(s, p, d, &dp, &dd);
                    if (!(k > 0.0) || !isfinite(k) || !isfinite(dp) || !isfinite(dd))
                        return gb_error_set(GB_EDATA, "mesh surface: the interpolated stiffness is "
                                            "%.6g N/m at pitch fraction %.6g, compression %.6g m, "
                                            "between the nodes (%.6g, %.6g) and (%.6g, %.6g): the "
                                            "table changes too sharply there for a smooth surface "
                                            "(check its values)", k, p - floor(p), d, p0, d0,
                                            fmod(p1, 1.0), d1);
                }
        }
    }
    return GB_OK;
}

void gb_mesh_surface_grid(const gb_mesh_surface *s, size_t *np, size_t *nd,
                          const double **p, const double **delta, const double **k)
{
    if (s == NULL) {
        if (np) *np = 0;
        if (nd) *nd = 0;
        if (p) *p = NULL;
        if (delta) *delta = NULL;
        if (k) *k = NULL;
        return;
    }
    if (np) *np = s->ap.n;
    if (nd) *nd = s->ad.n;
    if (p) *p = s->ap.x;
    if (delta) *delta = s->ad.x;
    if (k) *k = s->k;
}

/* ---- the long-form CSV ------------------------------------------------------ */

static const char *const surface_cols[] = { "pitch_fraction", "delta_m", "stiffness_N_per_m" };

typedef struct row { double p, d, k; size_t line; } row;

static int cmp_row(const void *a, const void *b)
{
    const row *x = a, *y = b;
    if (x->p != y->p)
        return x->p < y->p ? -1 : 1;
    if (x->d != y->d)
        return x->d < y->d ? -1 : 1;
    return x->line < y->line ? -1 : (x->line > y->line);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y);
}

gb_mesh_surface *gb_mesh_surface_load(const char *path)
{
    gb_mesh_csv r;
    row *rows = NULL;
    double *ps = NULL, *ds = NULL, *ks = NULL;
    gb_mesh_surface *s = NULL;
    size_t n = 0, cap = 0;
    if (gb_mesh_csv_open(&r, path) != GB_OK)
        return NULL;
    int got = gb_mesh_csv_next(&r);
    if (got < 0)
        goto done;
    if (got == 0) {
        gb_error_set(GB_EDATA, "'%s': empty file (expected the header '%s,%s,%s')", path,
                     surface_cols[0], surface_cols[1], surface_cols[2]);
        goto done;
    }
    if (gb_mesh_csv_header(&r, surface_cols, 3) != GB_OK)
        goto done;
    while ((got = gb_mesh_csv_next(&r)) == 1) {
        double v[3];
        if (gb_mesh_csv_numbers(&r, surface_cols, v, 3) != GB_OK)
            goto done;
        if (!(v[0] >= 0.0 && v[0] < 1.0)) {
            gb_error_set(GB_EDATA, "'%s' line %zu: pitch fraction %.17g is not in [0, 1)", path, r.lineno, v[0]);
            goto done;
        }
        if (!(v[1] > 0.0)) {
            gb_error_set(GB_EDATA, "'%s' line %zu: compression %.17g m is not positive", path, r.lineno, v[1]);
            goto done;
        }
        if (!(v[2] > 0.0)) {
            gb_error_set(GB_EDATA, "'%s' line %zu: stiffness %.17g N/m is not positive", path, r.lineno, v[2]);
            goto done;
        }
        if (n == GB_MESH_CSV_ROWS_MAX) {
            gb_error_set(GB_EDATA, "'%s' line %zu: more than %d data rows (not a mesh stiffness "
                         "surface?)", path, r.lineno, GB_MESH_CSV_ROWS_MAX);
            goto done;
        }
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 256;
            row *nr = nc > SIZE_MAX / sizeof *rows ? NULL : realloc(rows, nc * sizeof *rows);
            if (nr == NULL) {
                gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
                goto done;
            }
            rows = nr;
            cap = nc;
        }
        rows[n++] = (row){ v[0], v[1], v[2], r.lineno };
    }
    if (got < 0)
        goto done;
    if (n == 0) {
        gb_error_set(GB_EDATA, "'%s': no data rows after the header", path);
        goto done;
    }
    qsort(rows, n, sizeof *rows, cmp_row);
    for (size_t i = 1; i < n; i++)
        if (rows[i].p == rows[i - 1].p && rows[i].d == rows[i - 1].d) {
            gb_error_set(GB_EDATA, "'%s' line %zu: duplicate grid point (%.17g, %.17g), first on line %zu",
                         path, rows[i].line, rows[i].p, rows[i].d, rows[i - 1].line);
            goto done;
        }
    ps = malloc(n * sizeof *ps);
    ds = malloc(n * sizeof *ds);
    ks = malloc(n * sizeof *ks);
    if (!ps || !ds || !ks) {
        gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
        goto done;
    }
    size_t np = 0, nd = 0;
    for (size_t i = 0; i < n; i++) {
        if (i == 0 || rows[i].p != rows[i - 1].p)
            ps[np++] = rows[i].p;
        ds[i] = rows[i].d;
    }
    qsort(ds, n, sizeof *ds, cmp_double);
    for (size_t i = 0; i < n; i++)
        if (i == 0 || ds[i] != ds[nd - 1])
            ds[nd++] = ds[i];
    /* rows are sorted by (p, delta): a rectangular grid is np runs each equal to ds */
    size_t at = 0;
    for (size_t i = 0; i < np; i++)
        for (size_t j = 0; j < nd; j++) {
            if (at >= n || rows[at].p != ps[i] || rows[at].d != ds[j]) {
                gb_error_set(GB_EDATA, "'%s': not a rectangular grid: missing grid point "
                             "(pitch_fraction %.17g, delta_m %.17g)", path, ps[i], ds[j]);
                goto done;
            }
            ks[at] = rows[at].k;
            at++;
        }
    /* a grid that can describe the mesh: over a whole pitch (a file cut after a pitch
     * position is still rectangular), and along the compression */
    if (gb_mesh_check_pitch_cover(path, ps, np) != GB_OK)
        goto done;
    if (nd < 2) {
        gb_error_set(GB_EDATA, "'%s': one compression (delta_m %.6g) per pitch position: at least 2 "
                     "are needed (a stiffness that does not depend on the load is "
                     "stiffness.mesh_constant_N_per_m)", path, ds[0]);
        goto done;
    }
    for (size_t j = 0; j + 1 < nd; j++)
        if (ds[j + 1] - ds[j] < 1e-9 * ds[j + 1]) {
            gb_error_set(GB_EDATA, "'%s': compressions %.17g and %.17g m differ by less than 1e-9 "
                         "of their value (one compression written twice with different rounding?)",
                         path, ds[j], ds[j + 1]);
            goto done;
        }
    s = gb_mesh_surface_create(ps, np, ds, nd, ks);
    if (s == NULL)
        gb_error_prefix("'%s': ", path);
done:
    gb_mesh_csv_close(&r);
    free(rows); free(ps); free(ds); free(ks);
    return s;
}

int gb_mesh_surface_print(const gb_mesh_surface *s, FILE *out, const char *comment)
{
    if (s == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "no mesh surface or stream to write");
    if (comment != NULL) {
        const char *c = comment;
        while (*c) {
            size_t len = strcspn(c, "\n");
            fprintf(out, len ? "# %.*s\n" : "#\n", (int)len, c);
            c += len;
            if (*c == '\n')
                c++;
        }
    }
    fprintf(out, "%s,%s,%s\n", surface_cols[0], surface_cols[1], surface_cols[2]);
    for (size_t i = 0; i < s->ap.n; i++)
        for (size_t j = 0; j < s->ad.n; j++)
            fprintf(out, "%.17g,%.17g,%.17g\n", s->ap.x[i], s->ad.x[j], s->k[i * s->ad.n + j]);
    if (ferror(out))
        return gb_error_set(GB_EIO, "cannot write the mesh surface");
    return GB_OK;
}

int gb_mesh_surface_write_comment(const gb_mesh_surface *s, const char *path, const char *comment)
{
    if (s == NULL)
        return gb_error_set(GB_EINVAL, "no mesh surface to write");
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL)
        return gb_error_code();
    if (gb_mesh_surface_print(s, gb_atomic_stream(f), comment) != GB_OK) {
        gb_atomic_abort(f);
        return gb_error_set(GB_EIO, "cannot write '%s'", path);
    }
    return gb_atomic_commit(f);
}

int gb_mesh_surface_write(const gb_mesh_surface *s, const char *path)
{
    return gb_mesh_surface_write_comment(s, path, NULL);
}

/* ---- zones ------------------------------------------------------------------ */

enum { ZONE_SAMPLES = 2048 };

int gb_mesh_surface_zones(const gb_mesh_surface *s, gb_mesh_zone *zones, size_t max_zones,
                          size_t *n_zones)
{
    if (s == NULL || n_zones == NULL || (zones == NULL && max_zones > 0))
        return gb_error_set(GB_EINVAL, "mesh surface zones: NULL argument");
    double m[ZONE_SAMPLES], lo = INFINITY, hi = -INFINITY, mean = 0.0;
    for (size_t i = 0; i < ZONE_SAMPLES; i++) {
        double acc = 0.0;
        for (size_t j = 0; j < s->ad.n; j++)
            acc += gb_mesh_surface_eval(s, (double)i / ZONE_SAMPLES, s->ad.x[j], NULL, NULL);
        m[i] = acc / (double)s->ad.n;
        lo = fmin(lo, m[i]);
        hi = fmax(hi, m[i]);
        mean += m[i] / ZONE_SAMPLES;
    }
    if (hi - lo < 0.01 * mean) {
        *n_zones = 1;
        if (max_zones > 0)
            zones[0] = (gb_mesh_zone){ 0.0, 1.0, 0, mean };
        return GB_OK;
    }
    double mid = 0.5 * (lo + hi);
    /* crossings between sample i and i + 1 (periodically), placed linearly */
    size_t count = 0, first = ZONE_SAMPLES;
    for (size_t i = 0; i < ZONE_SAMPLES; i++) {
        size_t ip = (i + 1) % ZONE_SAMPLES;
        if ((m[i] > mid) != (m[ip] > mid)) {
            if (first == ZONE_SAMPLES)
                first = i;
            count++;
        }
    }
    *n_zones = count;
    size_t z = 0, start = first;
    double pstart = 0.0;
    for (size_t step = 0; step <= ZONE_SAMPLES; step++) {
        size_t i = (first + step) % ZONE_SAMPLES, ip = (i + 1) % ZONE_SAMPLES;
        if ((m[i] > mid) == (m[ip] > mid))
            continue;
        double t = (mid - m[i]) / (m[ip] - m[i]);
        double pc = ((double)i + t) / ZONE_SAMPLES;
        if (pc >= 1.0)
            pc -= 1.0;
        if (step > 0) {
            /* the zone between the previous crossing and this one */
            double acc = 0.0;
            size_t cnt = 0;
            for (size_t q = (start + 1) % ZONE_SAMPLES;; q = (q + 1) % ZONE_SAMPLES) {
                acc += m[q];
                cnt++;
                if (q == i)
                    break;
            }
            if (z < max_zones)
                zones[z] = (gb_mesh_zone){ pstart, pc, m[i] > mid, acc / (double)cnt };
            z++;
            if (z == count)
                break;
        }
        start = i;
        pstart = pc;
    }
    /* zones were collected from the first crossing on; none wraps except possibly the
     * last, so they are already in order of p_start */
    return GB_OK;
}
