/* The shaft angle theta(t) through the edge times (docs/tach.md): a not-a-knot cubic spline
 * (smooth, fourth-order accurate between pulses, no end-condition artefact), its
 * monotonicity checked exactly, and the fast inverse t(theta) the angle domain needs. The
 * transmission error lives in this spline's accuracy between pulses. */
#include "gearbench/tach.h"
#include "gearbench/error.h"
#include "tach_internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct gb_shaft_angle {
    size_t n;
    double *t, *y, *s;   /* knots, angles, slopes dtheta/dt at the knots */
};

void gb_shaft_angle_destroy(gb_shaft_angle *sa)
{
    if (sa == NULL)
        return;
    free(sa->t);
    free(sa->y);
    free(sa->s);
    free(sa);
}

/* slopes of the not-a-knot spline (the first-derivative form of de Boor / MATLAB's
 * spline): a tridiagonal system, solved with partial pivoting since the end rows are
 * not diagonally dominant */
static int spline_slopes(const double *x, const double *y, size_t n, double *s)
{
    double *dl = malloc((n - 1) * sizeof *dl), *d = malloc(n * sizeof *d);
    double *du = malloc((n - 1) * sizeof *du);
    if (dl == NULL || d == NULL || du == NULL) {
        free(dl); free(d); free(du);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
#define H(i) (x[(i) + 1] - x[(i)])
#define DEL(i) ((y[(i) + 1] - y[(i)]) / H(i))
    for (size_t i = 1; i + 1 < n; i++) {
        dl[i - 1] = H(i);
        d[i] = 2.0 * (H(i - 1) + H(i));
        du[i] = H(i - 1);
        s[i] = 3.0 * (H(i) * DEL(i - 1) + H(i - 1) * DEL(i));
    }
    double h0 = H(0), h1 = H(1);
    d[0] = h1;
    du[0] = h0 + h1;
    s[0] = (h1 * (3.0 * h0 + 2.0 * h1) * DEL(0) + h0 * h0 * DEL(1)) / (h0 + h1);
    double ha = H(n - 3), hb = H(n - 2);
    dl[n - 2] = ha + hb;
    d[n - 1] = ha;
    s[n - 1] = (hb * hb * DEL(n - 3) + ha * (2.0 * ha + 3.0 * hb) * DEL(n - 2)) / (ha + hb);
#undef H
#undef DEL
    lapack_int info = LAPACKE_dgtsv(LAPACK_COL_MAJOR, (lapack_int)n, 1, dl, d, du, s, (lapack_int)n);
    free(dl); free(d); free(du);
    if (info != 0)
        return gb_error_set(GB_EDATA, "shaft angle spline system is singular (LAPACK info %d)", (int)info);
    return GB_OK;
}

/* cubic coefficients of piece i in u = t - t_i: y_i + s_i u + c2 u^2 + c3 u^3 */
static inline void piece(const gb_shaft_angle *sa, size_t i, double *c2, double *c3)
{
    double h = sa->t[i + 1] - sa->t[i];
    double del = (sa->y[i + 1] - sa->y[i]) / h;
    *c2 = (3.0 * del - 2.0 * sa->s[i] - sa->s[i + 1]) / h;
    *c3 = (sa->s[i] + sa->s[i + 1] - 2.0 * del) / (h * h);
}

gb_shaft_angle *gb_shaft_angle_create(const double *t, const double *theta, size_t n)
{
    if (t == NULL || theta == NULL || n < 4) {
        gb_error_set(GB_EINVAL, "a shaft angle spline needs at least 4 knots, not %zu", n);
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(t[i]) || !isfinite(theta[i])) {
            gb_error_set(GB_EINVAL, "shaft angle knot %zu is not finite", i);
            return NULL;
        }
        if (i > 0 && (!(t[i] > t[i - 1]) || !(theta[i] > theta[i - 1]))) {
            gb_error_set(GB_EINVAL, "shaft angle knots are not strictly increasing at knot %zu "
                         "(t = %.9g s)", i, t[i]);
            return NULL;
        }
    }
    gb_shaft_angle *sa = calloc(1, sizeof *sa);
    if (sa == NULL || (sa->t = malloc(n * sizeof *sa->t)) == NULL ||
        (sa->y = malloc(n * sizeof *sa->y)) == NULL || (sa->s = malloc(n * sizeof *sa->s)) == NULL) {
        gb_shaft_angle_destroy(sa);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    sa->n = n;
    memcpy(sa->t, t, n * sizeof *t);
    memcpy(sa->y, theta, n * sizeof *theta);
    if (spline_slopes(sa->t, sa->y, n, sa->s) != GB_OK) {
        gb_shaft_angle_destroy(sa);
        return NULL;
    }
    /* monotone: the derivative s + 2 c2 u + 3 c3 u^2 stays > 0 on every piece */
    for (size_t i = 0; i + 1 < n; i++) {
        double c2, c3, h = sa->t[i + 1] - sa->t[i];
        piece(sa, i, &c2, &c3);
        double dmin = fmin(sa->s[i], sa->s[i + 1]);
        if (c3 > 0.0) {
            double u = -c2 / (3.0 * c3);
            if (u > 0.0 && u < h)
                dmin = fmin(dmin, sa->s[i] + u * (2.0 * c2 + 3.0 * c3 * u));
        }
        if (!(dmin > 0.0)) {
            gb_error_set(GB_EDATA, "the shaft angle spline is not monotone between t = %.6f and "
                         "%.6f s (speed %.3g rad/s): edge times are inconsistent", sa->t[i],
                         sa->t[i + 1], dmin);
            gb_shaft_angle_destroy(sa);
            return NULL;
        }
    }
    return sa;
}

static size_t find_piece(const gb_shaft_angle *sa, double t)
{
    size_t lo = 0, hi = sa->n - 1;   /* t_lo <= t < t_hi */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (sa->t[mid] <= t)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

static double clamp_t(const gb_shaft_angle *sa, double t)
{
    if (!(t > sa->t[0]))
        return sa->t[0];
    if (t > sa->t[sa->n - 1])
        return sa->t[sa->n - 1];
    return t;
}

double gb_shaft_angle_at(const gb_shaft_angle *sa, double t)
{
    if (sa == NULL || isnan(t))
        return NAN;
    t = clamp_t(sa, t);
    size_t i = find_piece(sa, t);
    double c2, c3, u = t - sa->t[i];
    piece(sa, i, &c2, &c3);
    return sa->y[i] + u * (sa->s[i] + u * (c2 + u * c3));
}

double gb_shaft_angle_at_walk(const gb_shaft_angle *sa, double t, gb_shaft_angle_walk *w)
{
    if (sa == NULL || isnan(t))
        return NAN;
    t = clamp_t(sa, t);
    /* find_piece's answer: the largest i <= n - 2 with t_i <= t; the walk's piece or
     * the next one when t ascends, a binary search otherwise */
    size_t i = w->i, last = sa->n - 2;
    if (i > last || !(sa->t[i] <= t))
        i = find_piece(sa, t);
    else if (i < last && !(t < sa->t[i + 1]))
        i = i + 1 < last && !(t < sa->t[i + 2]) ? find_piece(sa, t) : i + 1;
    if (i != w->i || !w->ready) {
        w->i = i;
        w->ready = 1;
        piece(sa, i, &w->c2, &w->c3);
    }
    double u = t - sa->t[i];
    return sa->y[i] + u * (sa->s[i] + u * (w->c2 + u * w->c3));
}

const double *gb_shaft_angle_knot_slopes(const gb_shaft_angle *sa, size_t *n)
{
    if (n != NULL)
        *n = sa != NULL ? sa->n : 0;
    return sa != NULL ? sa->s : NULL;
}

double gb_shaft_angle_speed(const gb_shaft_angle *sa, double t)
{
    if (sa == NULL || isnan(t))
        return NAN;
    t = clamp_t(sa, t);
    size_t i = find_piece(sa, t);
    double c2, c3, u = t - sa->t[i];
    piece(sa, i, &c2, &c3);
    return sa->s[i] + u * (2.0 * c2 + 3.0 * c3 * u);
}

void gb_shaft_angle_range(const gb_shaft_angle *sa, double *t0, double *t1,
                          double *theta0, double *theta1)
{
    if (sa == NULL) {
        if (t0) *t0 = NAN;
        if (t1) *t1 = NAN;
        if (theta0) *theta0 = NAN;
        if (theta1) *theta1 = NAN;
        return;
    }
    if (t0) *t0 = sa->t[0];
    if (t1) *t1 = sa->t[sa->n - 1];
    if (theta0) *theta0 = sa->y[0];
    if (theta1) *theta1 = sa->y[sa->n - 1];
}

/* The inversion walk: the piece holding the last target and its cubic coefficients,
 * recomputed only when the walk moves on (about 40 grid angles per piece). a = c2/s,
 * b = c3/s, r = 1/s (s = the piece's start slope, > 0 on a monotone spline) serve the
 * starting guess. */
typedef struct inverse_walk {
    size_t i;
    double c2, c3, a, b, r;
} inverse_walk;

static void walk_piece(const gb_shaft_angle *sa, inverse_walk *w, size_t i)
{
    w->i = i;
    piece(sa, i, &w->c2, &w->c3);
    w->r = 1.0 / sa->s[i];
    w->a = w->c2 * w->r;
    w->b = w->c3 * w->r;
}

static void walk_init(const gb_shaft_angle *sa, inverse_walk *w)
{
    walk_piece(sa, w, 0);
}

/* t with theta(t) = target, target in [y_0, y_{n-1}] and not below the last one */
static inline double walk_invert(const gb_shaft_angle *sa, inverse_walk *w, double target)
{
    size_t i = w->i;
    while (i + 2 < sa->n && sa->y[i + 1] < target)
        i++;
    if (i != w->i)
        walk_piece(sa, w, i);
    const double c2 = w->c2, c3 = w->c3, s0 = sa->s[i];
    double h = sa->t[i + 1] - sa->t[i], d = target - sa->y[i];
    /* Start from the reversed series of s u + c2 u^2 + c3 u^3 = d to third order,
     * u = D - a D^2 + (2 a^2 - b) D^3 with D = d / s: off by about 5 (a u)^3 u, where
     * a u is the speed's relative change over u (1e-3 on a real shaft), so one Newton
     * step usually ends at rounding level. */
    double D = d * w->r;
    double u = D * (1.0 + D * (-w->a + D * (2.0 * w->a * w->a - w->b)));
    if (!(u > 0.0 && u < h))
        u = h * d / (sa->y[i + 1] - sa->y[i]);
    /* bracketed Newton on y_i + s u + c2 u^2 + c3 u^3 = target, u in [0, h] */
    double lo = 0.0, hi = h;
    for (int it = 0; it < 60; it++) {
        double f = u * (s0 + u * (c2 + u * c3)) - d;
        if (f == 0.0)
            break;
        if (f < 0.0)
            lo = u;
        else
            hi = u;
        double df = s0 + u * (2.0 * c2 + 3.0 * c3 * u);
        double next = df > 0.0 ? u - f / df : -1.0;
        int newton = next > lo && next < hi;
        if (!newton)
            next = 0.5 * (lo + hi);
        double step = fabs(next - u);
        u = next;
        /* a Newton step leaves an error of about |f'' / 2 f'| step^2: stop when that
         * is below 1e-17 h, or when the step itself is below 1e-15 h */
        if (step <= 1e-15 * h || (newton && fabs(c2 + 3.0 * c3 * u) * step * step <= 1e-17 * h * df))
            break;
        if (hi - lo <= 1e-15 * h)
            break;
    }
    return sa->t[i] + u;
}

int gb_shaft_angle_times(const gb_shaft_angle *sa, const double *theta, size_t m, double *t_out)
{
    if (sa == NULL || (m > 0 && (theta == NULL || t_out == NULL)))
        return gb_error_set(GB_EINVAL, "gb_shaft_angle_times: NULL argument");
    const double y0 = sa->y[0], y1 = sa->y[sa->n - 1];
    for (size_t j = 0; j < m; j++) {
        if (!(theta[j] >= y0 && theta[j] <= y1))
            return gb_error_set(GB_EINVAL, "angle %.9g rad is outside the shaft angle range "
                                "[%.9g, %.9g]", theta[j], y0, y1);
        if (j > 0 && theta[j] < theta[j - 1])
            return gb_error_set(GB_EINVAL, "angles to invert are not ascending at %zu", j);
    }
    inverse_walk w;
    walk_init(sa, &w);
    for (size_t j = 0; j < m; j++)
        t_out[j] = walk_invert(sa, &w, theta[j]);
    return GB_OK;
}

/* The grid angle j of a uniform grid: the same expression wherever it is needed */
static inline double grid_angle(double theta0, double j, double per_rev)
{
    return theta0 + 2.0 * M_PI * j / per_rev;
}

/* The fast inversion of the points [0, count) of one piece (angles theta0 + 2 pi
 * (j0 + k) / per_rev, k < count): walk_invert's starting series and `steps` (1 or 2, a
 * constant after inlining) Newton steps, or (steps = 0) the reversed series to fifth
 * order, u = D - a D^2 + (2 a^2 - b) D^3 + 5 a (b - a^2) D^4 + (14 a^4 - 21 a^2 b +
 * 3 b^2) D^5, alone; no branch, so that the loop vectorises. */
static inline void invert_fast(const gb_shaft_angle *sa, const inverse_walk *w, size_t i,
                               double theta0, double pr, double dj0, int count, int steps,
                               double *out)
{
    const double c2 = w->c2, c3 = w->c3, s0 = sa->s[i], r = w->r, pa = w->a, pb = w->b;
    const double t0 = sa->t[i], y0 = sa->y[i], h = sa->t[i + 1] - t0;
    /* the fifth-order series' coefficients (steps = 0) */
    const double k2 = 2.0 * pa * pa - pb, k3 = 5.0 * pa * (pb - pa * pa),
                 k4 = 14.0 * pa * pa * pa * pa - 21.0 * pa * pa * pb + 3.0 * pb * pb;
    for (int k = 0; k < count; k++) {
        /* j as a double, exactly, from an int (which vectorises) */
        double d = grid_angle(theta0, dj0 + (double)k, pr) - y0, D = d * r;
        double u = steps == 0 ? D * (1.0 + D * (-pa + D * (k2 + D * (k3 + D * k4))))
                              : D * (1.0 + D * (-pa + D * (2.0 * pa * pa - pb)));
        for (int it = 0; it < steps; it++) {
            double f = u * (s0 + u * (c2 + u * c3)) - d;
            double df = s0 + u * (2.0 * c2 + 3.0 * c3 * u);
            u -= f / df;
        }
        u = u > 0.0 ? u : 0.0;
        u = u < h ? u : h;
        out[k] = t0 + u;
    }
}

/* The times of grid points [j0, j1) of a uniform grid, all in piece i (their angles in
 * [y_i, y_{i+1}], ascending). With a = c2/s and b = c3/s over the piece's length h,
 * the series is off by about 5 (a h)^3 h, and a Newton step takes an error e to about
 * |a| e^2: |a| h <= 1e-3 and |b| h^2 <= 1e-6 (5e-9 h) need one step to end below
 * 1e-19 h, |a| h <= 3e-2 and |b| h^2 <= 1e-3 (1.4e-4 h, then 5e-10 h) two. There the
 * slope stays within 7 % of s, so every Newton step is well defined and the root lies
 * in [0, h]: the clamp only removes rounding. Other pieces (a shaft changing speed by
 * more than 3 % within one pulse) go through walk_invert. The AVX2 clone computes the
 * same bits (IEEE operations, no contraction in ISO C). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static void invert_piece(const gb_shaft_angle *sa, inverse_walk *w, size_t i, double theta0,
                         size_t per_rev, size_t j0, size_t j1, size_t base, double *t_out)
{
    if (i != w->i)
        walk_piece(sa, w, i);
    const double h = sa->t[i + 1] - sa->t[i], ah = fabs(w->a) * h, bh = fabs(w->b) * h * h;
    if (j1 - j0 <= (size_t)INT32_MAX && ah <= 3e-2 && bh <= 1e-3) {
        /* a piece holds a few hundred points at most */
        const int count = (int)(j1 - j0);
        /* the fifth-order series is off by its sixth-order term, (42 a^5 - 84 a^3 b +
         * 28 a b^2) D^6, at most (42 ah^5 + 84 ah^3 bh + 28 ah bh^2) h (1.03 of it
         * with D up to h (1 + ah + bh) and the terms beyond, checked against long
         * double roots over ah <= 1e-3, bh <= 1e-6): twice that below 2^-54 t_i, a
         * quarter of the least ulp of t_i + u, needs no Newton step (a steady shaft:
         * the bench's 2 % speed swing at 1.3 Hz has ah = 1.6e-4 and bh = 9e-7, an
         * error of 4e-15 h) */
        const double e6 = 2.0 * (42.0 * ah * ah * ah * ah * ah + 84.0 * ah * ah * ah * bh +
                                 28.0 * ah * bh * bh) * h;
        if (ah <= 1e-3 && bh <= 1e-6 && e6 <= 0x1p-54 * sa->t[i])
            invert_fast(sa, w, i, theta0, (double)per_rev, (double)j0, count, 0, t_out + (j0 - base));
        else if (ah <= 1e-3 && bh <= 1e-6)
            invert_fast(sa, w, i, theta0, (double)per_rev, (double)j0, count, 1, t_out + (j0 - base));
        else
            invert_fast(sa, w, i, theta0, (double)per_rev, (double)j0, count, 2, t_out + (j0 - base));
        return;
    }
    for (size_t j = j0; j < j1; j++)
        t_out[j - base] = walk_invert(sa, w, grid_angle(theta0, (double)j, (double)per_rev));
}

int gb_shaft_angle_times_uniform(const gb_shaft_angle *sa, double theta0, size_t per_rev,
                                 size_t m, double *t_out)
{
    if (sa == NULL || per_rev == 0 || (m > 0 && t_out == NULL))
        return gb_error_set(GB_EINVAL, "gb_shaft_angle_times_uniform: bad argument");
    size_t piece = 0;
    return gb_shaft_angle_times_uniform_range(sa, theta0, per_rev, 0, m, t_out, &piece);
}

int gb_shaft_angle_times_uniform_range(const gb_shaft_angle *sa, double theta0, size_t per_rev,
                                       size_t j0, size_t j1, double *t_out, size_t *piece)
{
    if (sa == NULL || per_rev == 0 || j1 < j0 || (j1 > j0 && t_out == NULL) || piece == NULL)
        return gb_error_set(GB_EINVAL, "gb_shaft_angle_times_uniform: bad argument");
    if (j1 == j0)
        return GB_OK;
    const size_t m = j1;
    /* the angles ascend (rounding is monotone), so the ends bound them all */
    const double y0 = sa->y[0], y1 = sa->y[sa->n - 1];
    const double pr = (double)per_rev, first = grid_angle(theta0, (double)j0, pr),
                 last = grid_angle(theta0, (double)(m - 1), pr);
    if (!(first >= y0 && first <= y1))
        return gb_error_set(GB_EINVAL, "angle %.9g rad is outside the shaft angle range "
                            "[%.9g, %.9g]", first, y0, y1);
    if (!(last >= y0 && last <= y1))
        return gb_error_set(GB_EINVAL, "angle %.9g rad is outside the shaft angle range "
                            "[%.9g, %.9g]", last, y0, y1);
    /* the walk starts at the hint, or before it, at a piece that starts below the
     * first angle: every piece before that ends below it too, so the walk from 0 would
     * pass them all and find the same piece */
    size_t i = *piece;
    if (i + 1 >= sa->n)
        i = 0;
    while (i > 0 && !(sa->y[i] < first))
        i--;
    inverse_walk w;
    walk_piece(sa, &w, i);
    /* piece by piece, as walk_invert assigns them: grid angle j goes to the first piece
     * i (from the previous one on) with angle_j <= y_{i+1}, the last piece taking the
     * rest */
    const double per_rad = (double)per_rev / (2.0 * M_PI);
    size_t j = j0;
    while (j < m) {
        while (i + 2 < sa->n && sa->y[i + 1] < grid_angle(theta0, (double)j, pr))
            i++;
        size_t end = m;
        if (i + 2 < sa->n) {
            /* the first j' > j with angle_j' > y_{i+1}: estimated, then settled exactly */
            double est = floor((sa->y[i + 1] - theta0) * per_rad);
            end = est < (double)j ? j : est >= (double)m ? m : (size_t)est;
            while (end > j && grid_angle(theta0, (double)(end - 1), pr) > sa->y[i + 1])
                end--;
            while (end < m && !(grid_angle(theta0, (double)end, pr) > sa->y[i + 1]))
                end++;
            if (end == j)
                end = j + 1; /* cannot happen: angle_j <= y_{i+1} here */
        }
        invert_piece(sa, &w, i, theta0, per_rev, j, end, j0, t_out);
        j = end;
    }
    *piece = i;
    return GB_OK;
}
