/* Sampling for uncertainty propagation (docs/uncertainty.md): draws of the library's
 * xoshiro256** (gb_rng, src/bench/synth_signal.c), the normal quantile (Acklam's
 * approximation refined by one Halley step), uniform and normal distributions, Latin
 * hypercube sampling, Saltelli's A/B/AB_i design and the Saltelli 2010 / Jansen 1999
 * estimators of first-order and total Sobol' indices, percentile bands. Pure arithmetic: no model, no files. */
#include "gearbench/sample.h"

#include "gearbench/error.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the generator ------------------------------------------------------------------ */

double gb_sample_uniform(gb_rng *r)
{
    return ((double)(gb_rng_u64(r) >> 11) + 0.5) * 0x1.0p-53;
}

uint64_t gb_sample_below(gb_rng *r, uint64_t n)
{
    if (n <= 1)
        return 0;
    /* 2^64 mod n: the outputs below it would make small values more likely */
    const uint64_t threshold = (0 - n) % n;
    for (;;) {
        uint64_t x = gb_rng_u64(r);
        if (x >= threshold)
            return x % n;
    }
}

/* ---- the normal distribution --------------------------------------------------------- */

double gb_normal_cdf(double x)
{
    return 0.5 * erfc(-x / M_SQRT2);
}

/* Acklam's approximation for p in (0, 0.5], refined: the tail's residual through erfc,
 * the centre's through erf of q = p - 0.5 (exact), so that x keeps its relative
 * accuracy near p = 0.5 where x is near 0. */
static double quantile_lower(double p)
{
    static const double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                -2.759285104469687e+02, 1.383577518672690e+02,
                                -3.066479806614716e+01, 2.506628277459239e+00};
    static const double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                -1.556989798598866e+02, 6.680131188771972e+01,
                                -1.328068155288572e+01};
    static const double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                -2.400758277161838e+00, -2.549732539343734e+00,
                                4.374664141464968e+00, 2.938163982698783e+00};
    static const double d[4] = {7.784695709041462e-03, 3.224671290700398e-01,
                                2.445134137142996e+00, 3.754408661907416e+00};
    const double p_low = 0.02425;
    double x, e;
    if (p < p_low) {
        double q = sqrt(-2.0 * log(p));
        x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
            ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
        e = 0.5 * erfc(-x / M_SQRT2) - p;
    } else {
        double q = p - 0.5, r = q * q;
        x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
            (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
        e = 0.5 * erf(x / M_SQRT2) - q;
    }
    /* Halley: u = e / phi(x); exp(x^2/2) overflows only below p ~ 1e-308, where the
     * approximation's 1.2e-9 stands */
    double g = exp(0.5 * x * x);
    if (isfinite(g)) {
        double u = e * sqrt(2.0 * M_PI) * g;
        x = x - u / (1.0 + 0.5 * x * u);
    }
    return x;
}

double gb_normal_quantile(double p)
{
    if (isnan(p) || p < 0.0 || p > 1.0)
        return NAN;
    if (p == 0.0)
        return -INFINITY;
    if (p == 1.0)
        return INFINITY;
    if (p > 0.5)
        return -quantile_lower(1.0 - p); /* 1 - p is exact for p > 0.5 (Sterbenz) */
    return quantile_lower(p);
}

/* ---- distributions ------------------------------------------------------------------- */

/* One finite number field of [s, end) (blanks around allowed); 0 on success. */
static int parse_field(const char *s, size_t len, double *out)
{
    char buf[64];
    while (len > 0 && (*s == ' ' || *s == '\t')) {
        s++;
        len--;
    }
    while (len > 0 && (s[len - 1] == ' ' || s[len - 1] == '\t'))
        len--;
    if (len == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    char *end;
    errno = 0;
    double v = strtod(buf, &end);
    if (*end != '\0' || errno != 0 || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int gb_dist_parse(const char *spec, gb_dist *d)
{
    if (spec == NULL || d == NULL)
        return gb_error_set(GB_EINVAL, "distribution: NULL argument");
    const char *c1 = strchr(spec, ':');
    const char *c2 = c1 != NULL ? strchr(c1 + 1, ':') : NULL;
    const char *name = spec;
    while (*name == ' ' || *name == '\t')
        name++;
    size_t nlen = c1 != NULL ? (size_t)(c1 - name) : strlen(name);
    while (nlen > 0 && (name[nlen - 1] == ' ' || name[nlen - 1] == '\t'))
        nlen--;
    gb_dist t = {0};
    const char *fa, *fb;
    if (nlen == 6 && strncmp(name, "normal", 6) == 0) {
        t.kind = GB_DIST_NORMAL;
        fa = "MEAN";
        fb = "SD";
    } else if (nlen == 7 && strncmp(name, "uniform", 7) == 0) {
        t.kind = GB_DIST_UNIFORM;
        fa = "LO";
        fb = "HI";
    } else {
        return gb_error_set(GB_EINVAL, "distribution '%s': not normal:MEAN:SD or uniform:LO:HI",
                            spec);
    }
    const char *form = t.kind == GB_DIST_NORMAL ? "normal:MEAN:SD" : "uniform:LO:HI";
    if (c1 == NULL || c2 == NULL || strchr(c2 + 1, ':') != NULL)
        return gb_error_set(GB_EINVAL, "distribution '%s': give %s (two numbers)", spec, form);
    if (parse_field(c1 + 1, (size_t)(c2 - c1 - 1), &t.a) != 0)
        return gb_error_set(GB_EINVAL, "distribution '%s': %s is not a finite number", spec, fa);
    if (parse_field(c2 + 1, strlen(c2 + 1), &t.b) != 0)
        return gb_error_set(GB_EINVAL, "distribution '%s': %s is not a finite number", spec, fb);
    if (t.kind == GB_DIST_NORMAL && !(t.b > 0.0))
        return gb_error_set(GB_EINVAL, "distribution '%s': SD must be > 0, not %g", spec, t.b);
    if (t.kind == GB_DIST_UNIFORM && !(t.a < t.b))
        return gb_error_set(GB_EINVAL, "distribution '%s': LO must be < HI (%g >= %g)", spec, t.a,
                            t.b);
    *d = t;
    return GB_OK;
}

static int dist_ok(const gb_dist *d)
{
    if (d == NULL || !isfinite(d->a) || !isfinite(d->b))
        return 0;
    return (d->kind == GB_DIST_NORMAL && d->b > 0.0) || (d->kind == GB_DIST_UNIFORM && d->a < d->b);
}

/* The shortest %.Ng (N = 15, 16, 17) that strtod reads back as v. */
static void shortest(double v, char *buf, size_t n)
{
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buf, n, "%.*g", digits, v);
        if (strtod(buf, NULL) == v)
            return;
    }
}

int gb_dist_format(const gb_dist *d, char *buf, size_t n)
{
    if (!dist_ok(d) || buf == NULL)
        return gb_error_set(GB_EINVAL, "distribution: not a valid distribution");
    char a[32], b[32];
    shortest(d->a, a, sizeof a);
    shortest(d->b, b, sizeof b);
    int w = snprintf(buf, n, "%s:%s:%s", d->kind == GB_DIST_NORMAL ? "normal" : "uniform", a, b);
    if (w < 0 || (size_t)w >= n)
        return gb_error_set(GB_EINVAL, "distribution: buffer too small");
    return GB_OK;
}

double gb_dist_quantile(const gb_dist *d, double u)
{
    if (!dist_ok(d) || !(u > 0.0 && u < 1.0))
        return NAN;
    if (d->kind == GB_DIST_UNIFORM)
        return d->a + u * (d->b - d->a);
    double z = gb_normal_quantile(u);
    if (z < -GB_DIST_NORMAL_TAIL)
        z = -GB_DIST_NORMAL_TAIL;
    if (z > GB_DIST_NORMAL_TAIL)
        z = GB_DIST_NORMAL_TAIL;
    return d->a + d->b * z;
}

void gb_dist_support(const gb_dist *d, double *lo, double *hi)
{
    double l = NAN, h = NAN;
    if (dist_ok(d)) {
        if (d->kind == GB_DIST_UNIFORM) {
            l = d->a;
            h = d->b;
        } else {
            l = d->a - GB_DIST_NORMAL_TAIL * d->b;
            h = d->a + GB_DIST_NORMAL_TAIL * d->b;
        }
    }
    if (lo != NULL)
        *lo = l;
    if (hi != NULL)
        *hi = h;
}

void gb_dist_moments(const gb_dist *d, double *mean, double *sd)
{
    double m = NAN, s = NAN;
    if (dist_ok(d)) {
        if (d->kind == GB_DIST_UNIFORM) {
            m = 0.5 * (d->a + d->b);
            s = (d->b - d->a) / sqrt(12.0);
        } else {
            m = d->a;
            s = d->b;
        }
    }
    if (mean != NULL)
        *mean = m;
    if (sd != NULL)
        *sd = s;
}

/* ---- Latin hypercube ----------------------------------------------------------------- */

int gb_lhs(size_t n, size_t d, uint64_t seed, double *u)
{
    if (n == 0 || d == 0 || u == NULL)
        return gb_error_set(GB_EINVAL, "Latin hypercube: %zu points in %zu dimensions", n, d);
    if (n > SIZE_MAX / d / sizeof(double))
        return gb_error_set(GB_ENOMEM, "Latin hypercube: %zu x %zu points overflow", n, d);
    size_t *perm = malloc(n * sizeof *perm);
    if (perm == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    gb_rng r;
    gb_rng_seed(&r, seed, GB_SAMPLE_STREAM_LHS);
    for (size_t j = 0; j < d; j++) {
        for (size_t i = 0; i < n; i++)
            perm[i] = i;
        for (size_t i = n - 1; i > 0; i--) {
            size_t k = (size_t)gb_sample_below(&r, (uint64_t)i + 1);
            size_t t = perm[i];
            perm[i] = perm[k];
            perm[k] = t;
        }
        for (size_t i = 0; i < n; i++) {
            double v = ((double)perm[i] + gb_sample_uniform(&r)) / (double)n;
            /* m + r can round up to m + 1 when r is within m 2^-53 of 1: keep the
             * point inside its stratum [m/n, (m+1)/n) */
            if (v >= (double)(perm[i] + 1) / (double)n)
                v = nextafter((double)(perm[i] + 1) / (double)n, 0.0);
            u[i * d + j] = v;
        }
    }
    free(perm);
    return GB_OK;
}

/* ---- Saltelli's design --------------------------------------------------------------- */

size_t gb_saltelli_rows(size_t n, size_t d)
{
    if (n == 0 || d == 0 || d > SIZE_MAX - 2 || n > SIZE_MAX / (d + 2))
        return 0;
    return n * (d + 2);
}

int gb_saltelli_design(size_t n, size_t d, uint64_t seed, double *u)
{
    if (n == 0 || d == 0 || u == NULL)
        return gb_error_set(GB_EINVAL, "Saltelli design: %zu base samples in %zu dimensions", n, d);
    size_t rows = gb_saltelli_rows(n, d);
    if (rows == 0 || d > SIZE_MAX / 2 || rows > SIZE_MAX / d / sizeof(double))
        return gb_error_set(GB_ENOMEM, "Saltelli design: %zu x %zu overflows", n, d);
    double *ab = malloc(n * 2 * d * sizeof *ab);
    if (ab == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = gb_lhs(n, 2 * d, seed, ab);
    if (rc != GB_OK) {
        free(ab);
        return rc;
    }
    for (size_t j = 0; j < n; j++) {
        const double *a = &ab[j * 2 * d], *b = a + d;
        memcpy(&u[j * d], a, d * sizeof *u);
        memcpy(&u[(n + j) * d], b, d * sizeof *u);
        for (size_t i = 0; i < d; i++) {
            double *row = &u[((2 + i) * n + j) * d];
            memcpy(row, a, d * sizeof *u);
            row[i] = b[i];
        }
    }
    free(ab);
    return GB_OK;
}

/* ---- Sobol' indices ------------------------------------------------------------------- */

/* The estimates over the base samples idx[m] (resamples repeat them). */
static void sobol_once(const double *y, size_t n, size_t d, const size_t *idx, size_t m,
                       double *S, double *ST, double *mean_out, double *var_out)
{
    double f0 = 0.0;
    for (size_t t = 0; t < m; t++)
        f0 += y[idx[t]] + y[n + idx[t]];
    f0 /= (double)(2 * m);
    double v = 0.0;
    for (size_t t = 0; t < m; t++) {
        double a = y[idx[t]] - f0, b = y[n + idx[t]] - f0;
        v += a * a + b * b;
    }
    v /= (double)(2 * m);
    if (mean_out != NULL)
        *mean_out = f0;
    if (var_out != NULL)
        *var_out = v;
    for (size_t i = 0; i < d; i++) {
        double s1 = 0.0, st = 0.0;
        for (size_t t = 0; t < m; t++) {
            size_t j = idx[t];
            double a = y[j] - f0, b = y[n + j] - f0, ab = y[(2 + i) * n + j] - f0;
            s1 += b * (ab - a);
            st += (a - ab) * (a - ab);
        }
        S[i] = v > 0.0 ? s1 / (double)m / v : NAN;
        ST[i] = v > 0.0 ? st / (double)(2 * m) / v : NAN;
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Linear interpolation at h = (n - 1) p of sorted v[n] (n >= 1). */
static double percentile_sorted(const double *v, size_t n, double p)
{
    double h = (double)(n - 1) * p;
    size_t lo = (size_t)floor(h);
    if (lo >= n - 1)
        return v[n - 1];
    double f = h - (double)lo;
    return v[lo] + f * (v[lo + 1] - v[lo]);
}

int gb_sobol_indices(const double *y, size_t n, size_t d, double *S, double *ST, size_t n_boot,
                     uint64_t boot_seed, double *S_lo, double *S_hi, double *ST_lo, double *ST_hi,
                     gb_sobol_result *info)
{
    if (y == NULL || S == NULL || ST == NULL || n == 0 || d == 0)
        return gb_error_set(GB_EINVAL, "Sobol indices: NULL argument or an empty design");
    if (gb_saltelli_rows(n, d) == 0)
        return gb_error_set(GB_ENOMEM, "Sobol indices: %zu x %zu overflows", n, d);
    int want_boot = n_boot > 0 && S_lo != NULL && S_hi != NULL && ST_lo != NULL && ST_hi != NULL;
    size_t *idx = malloc(n * sizeof *idx), *rs = NULL;
    double *bs = NULL, *bt = NULL, *col = NULL;
    if (idx == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t m = 0;
    for (size_t j = 0; j < n; j++) {
        int ok = 1;
        for (size_t r = 0; r < d + 2 && ok; r++)
            ok = isfinite(y[r * n + j]);
        if (ok)
            idx[m++] = j;
    }
    for (size_t i = 0; i < d; i++) {
        S[i] = ST[i] = NAN;
        if (want_boot)
            S_lo[i] = S_hi[i] = ST_lo[i] = ST_hi[i] = NAN;
    }
    double mean = NAN, var = NAN;
    int rc = GB_OK;
    if (m >= 2) {
        sobol_once(y, n, d, idx, m, S, ST, &mean, &var);
        if (want_boot && var > 0.0) {
            rs = malloc(m * sizeof *rs);
            bs = malloc(n_boot * d * sizeof *bs);
            bt = malloc(n_boot * d * sizeof *bt);
            col = malloc(n_boot * sizeof *col);
            if (rs == NULL || bs == NULL || bt == NULL || col == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                goto done;
            }
            gb_rng r;
            gb_rng_seed(&r, boot_seed, GB_SAMPLE_STREAM_BOOT);
            for (size_t b = 0; b < n_boot; b++) {
                for (size_t t = 0; t < m; t++)
                    rs[t] = idx[gb_sample_below(&r, m)];
                sobol_once(y, n, d, rs, m, &bs[b * d], &bt[b * d], NULL, NULL);
            }
            for (size_t i = 0; i < d; i++) {
                for (int which = 0; which < 2; which++) {
                    const double *src = which == 0 ? bs : bt;
                    size_t k = 0;
                    for (size_t b = 0; b < n_boot; b++)
                        if (isfinite(src[b * d + i]))
                            col[k++] = src[b * d + i];
                    if (k == 0)
                        continue;
                    qsort(col, k, sizeof *col, cmp_double);
                    double lo = percentile_sorted(col, k, 0.025), hi = percentile_sorted(col, k, 0.975);
                    if (which == 0) {
                        S_lo[i] = lo;
                        S_hi[i] = hi;
                    } else {
                        ST_lo[i] = lo;
                        ST_hi[i] = hi;
                    }
                }
            }
        }
    }
done:
    if (info != NULL) {
        info->used = m;
        info->mean = mean;
        info->var = var;
    }
    free(idx);
    free(rs);
    free(bs);
    free(bt);
    free(col);
    return rc;
}

/* ---- percentile bands ---------------------------------------------------------------- */

int gb_sample_band_compute(const double *y, size_t n, gb_sample_band *out)
{
    if (out == NULL || (y == NULL && n > 0))
        return gb_error_set(GB_EINVAL, "sample band: NULL argument");
    double *v = malloc((n > 0 ? n : 1) * sizeof *v);
    if (v == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t k = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(y[i]))
            v[k++] = y[i];
    gb_sample_band b = {.n = k, .mean = NAN, .sd = NAN, .min = NAN, .p5 = NAN, .p50 = NAN,
                        .p95 = NAN, .max = NAN};
    if (k > 0) {
        double s = 0.0;
        for (size_t i = 0; i < k; i++)
            s += v[i];
        b.mean = s / (double)k;
        if (k > 1) {
            double q = 0.0;
            for (size_t i = 0; i < k; i++)
                q += (v[i] - b.mean) * (v[i] - b.mean);
            b.sd = sqrt(q / (double)(k - 1));
        }
        qsort(v, k, sizeof *v, cmp_double);
        b.min = v[0];
        b.max = v[k - 1];
        b.p5 = percentile_sorted(v, k, 0.05);
        b.p50 = percentile_sorted(v, k, 0.50);
        b.p95 = percentile_sorted(v, k, 0.95);
    }
    free(v);
    *out = b;
    return GB_OK;
}
