/* Operating laws of the model (docs/model.md, "Speed and torque laws"): the motor's
 * imposed speed or the load torque as a function of time, a linear ramp
 * "ramp:V0:V1:SECONDS" or a two-column CSV (time_s,value) interpolated linearly between
 * its points and held at its end values outside them. The speed law's integral (the
 * motor angle) is exact: piecewise quadratic, summed per segment. */
#include "gearbench/model.h"

#include "gearbench/error.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

struct gb_law {
    gb_law_kind kind;
    size_t n;          /* >= 2 points */
    double *t, *v;     /* [n] s, file units; t strictly increasing */
    double *cum;       /* [n] integral of v from t[0] to t[i] (file units x s) */
};

/* the range of a law's values, file units, and why (as gb_params' ranges) */
static int check_value(gb_law_kind kind, double v, const char *where)
{
    if (kind == GB_LAW_SPEED) {
        if (v > 0.0 && v <= 30000.0)
            return GB_OK;
        return gb_error_set(GB_ECONFIG, "%sspeed %g rpm is outside (0, 30000] rpm (a speed law "
                            "turns the worm: its tach pulses must come at every instant; worm "
                            "gear drives run below about 15000 rpm)", where, v);
    }
    if (v >= -1e6 && v <= 1e6)
        return GB_OK;
    return gb_error_set(GB_ECONFIG, "%storque %g N m is outside [-1e+06, 1e+06] N m (the largest "
                        "worm gear drives carry about 1e5 N m)", where, v);
}

static gb_law *law_alloc(gb_law_kind kind, size_t n)
{
    gb_law *L = calloc(1, sizeof *L);
    if (L == NULL || n > ((size_t)-1) / (3 * sizeof(double))) {
        free(L);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    L->kind = kind;
    L->n = n;
    L->t = malloc(n * sizeof *L->t);
    L->v = malloc(n * sizeof *L->v);
    L->cum = malloc(n * sizeof *L->cum);
    if (L->t == NULL || L->v == NULL || L->cum == NULL) {
        gb_law_destroy(L);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    return L;
}

static void law_finish(gb_law *L)
{
    L->cum[0] = 0.0;
    for (size_t i = 1; i < L->n; i++)
        L->cum[i] = L->cum[i - 1] + 0.5 * (L->v[i - 1] + L->v[i]) * (L->t[i] - L->t[i - 1]);
}

gb_law *gb_law_from_points(gb_law_kind kind, const double *t, const double *v, size_t n)
{
    if ((kind != GB_LAW_SPEED && kind != GB_LAW_TORQUE) || t == NULL || v == NULL) {
        gb_error_set(GB_EINVAL, "gb_law_from_points: bad kind or NULL array");
        return NULL;
    }
    if (n < 2) {
        gb_error_set(GB_EDATA, "a law needs at least 2 points (%zu given)", n);
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        char where[64];
        snprintf(where, sizeof where, "point %zu: ", i + 1);
        if (!isfinite(t[i]) || !isfinite(v[i])) {
            gb_error_set(GB_EDATA, "%stime or value is not a finite number", where);
            return NULL;
        }
        if (i > 0 && !(t[i] > t[i - 1])) {
            gb_error_set(GB_EDATA, "%stime %g s is not after the previous %g s (the times must "
                         "increase)", where, t[i], t[i - 1]);
            return NULL;
        }
        /* slopes and integrals stay finite: no point within a nanosecond of the last, no
         * time beyond 1e9 s (30 years) */
        if (!(fabs(t[i]) <= 1e9)) {
            gb_error_set(GB_EDATA, "%stime %g s is outside [-1e9, 1e9] s", where, t[i]);
            return NULL;
        }
        if (i > 0 && !(t[i] - t[i - 1] >= 1e-9)) {
            gb_error_set(GB_EDATA, "%stime %.17g s is within 1 ns of the previous %.17g s (the "
                         "points must be at least 1e-9 s apart)", where, t[i], t[i - 1]);
            return NULL;
        }
        if (check_value(kind, v[i], where) != GB_OK)
            return NULL;
    }
    gb_law *L = law_alloc(kind, n);
    if (L == NULL)
        return NULL;
    memcpy(L->t, t, n * sizeof *t);
    memcpy(L->v, v, n * sizeof *v);
    law_finish(L);
    return L;
}

/* strict number: the whole (trimmed) text, finite */
static int number(const char *s, const char *e, double *out)
{
    while (s < e && (*s == ' ' || *s == '\t'))
        s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n'))
        e--;
    if (s == e || e - s > 63)
        return -1;
    char buf[64];
    memcpy(buf, s, (size_t)(e - s));
    buf[e - s] = '\0';
    char *end;
    errno = 0;
    double v = strtod(buf, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

static gb_law *parse_ramp(gb_law_kind kind, const char *spec)
{
    const char *unit = kind == GB_LAW_SPEED ? "RPM" : "NM";
    const char *f[3], *e[3];
    const char *s = spec + 5;   /* after "ramp:" */
    int k = 0;
    for (;;) {
        const char *c = strchr(s, ':');
        if (k == 3)
            break;
        f[k] = s;
        e[k] = c ? c : s + strlen(s);
        k++;
        if (c == NULL)
            break;
        s = c + 1;
        if (k == 3) {   /* a fourth field */
            k = 4;
            break;
        }
    }
    double x[3];
    if (k != 3 || number(f[0], e[0], &x[0]) || number(f[1], e[1], &x[1]) ||
        number(f[2], e[2], &x[2])) {
        gb_error_set(GB_EINVAL, "'%s' is not ramp:%s0:%s1:SECONDS (three numbers after 'ramp:', "
                     "separated by ':')", spec, unit, unit);
        return NULL;
    }
    if (!(x[2] > 0.0)) {
        gb_error_set(GB_EINVAL, "'%s': the ramp's duration %g s must be > 0", spec, x[2]);
        return NULL;
    }
    for (int i = 0; i < 2; i++) {
        char where[32];
        snprintf(where, sizeof where, "%s%d", unit, i);
        if (check_value(kind, x[i], "") != GB_OK)
            return gb_error_prefix("'%s': %s: ", spec, where), NULL;
    }
    const double t[2] = {0.0, x[2]}, v[2] = {x[0], x[1]};
    gb_law *L = gb_law_from_points(kind, t, v, 2);
    if (L == NULL)
        gb_error_prefix("'%s': ", spec);
    return L;
}

/* FILE: lines "time_s,value"; an optional first line that is not two numbers (a header),
 * blank lines and lines starting with '#' skipped. */
static gb_law *read_file(gb_law_kind kind, const char *path)
{
    FILE *fp = fopen(path, "r");
    if (fp == NULL) {
        gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    size_t n = 0, cap = 0, line = 0;
    int header = 0;
    double *t = NULL, *v = NULL;
    char buf[512];
    int rc = GB_OK;
    while (fgets(buf, sizeof buf, fp) != NULL) {
        line++;
        size_t len = strlen(buf);
        if (len == sizeof buf - 1 && buf[len - 1] != '\n' && !feof(fp)) {
            rc = gb_error_set(GB_EDATA, "%s:%zu: line longer than %zu characters", path, line,
                              sizeof buf - 2);
            break;
        }
        if (memchr(buf, '\0', len) != NULL || len != strlen(buf)) {
            rc = gb_error_set(GB_EDATA, "%s:%zu: not a text file", path, line);
            break;
        }
        const char *s = buf;
        while (*s == ' ' || *s == '\t')
            s++;
        if (*s == '\0' || *s == '\n' || *s == '\r' || *s == '#')
            continue;
        const char *comma = strchr(s, ',');
        double a, b;
        if (comma == NULL || strchr(comma + 1, ',') != NULL || number(s, comma, &a) ||
            number(comma + 1, s + strlen(s), &b)) {
            if (n == 0 && !header) {   /* the header */
                header = 1;
                continue;
            }
            rc = gb_error_set(GB_EDATA, "%s:%zu: not 'time_s,%s' (two numbers separated by a "
                              "comma)", path, line, kind == GB_LAW_SPEED ? "rpm" : "torque_Nm");
            break;
        }
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 64;
            double *nt = realloc(t, nc * sizeof *t);
            if (nt == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            t = nt;
            double *nv = realloc(v, nc * sizeof *v);
            if (nv == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            v = nv;
            cap = nc;
        }
        if (n > 0 && !(a > t[n - 1])) {
            rc = gb_error_set(GB_EDATA, "%s:%zu: time %g s is not after the previous %g s (the "
                              "times must increase)", path, line, a, t[n - 1]);
            break;
        }
        if (check_value(kind, b, "") != GB_OK) {
            char msg[400];
            snprintf(msg, sizeof msg, "%s", gb_error_message());
            rc = gb_error_set(GB_EDATA, "%s:%zu: %s", path, line, msg);
            break;
        }
        t[n] = a;
        v[n] = b;
        n++;
    }
    if (rc == GB_OK && ferror(fp))
        rc = gb_error_set(GB_EIO, "cannot read '%s'", path);
    fclose(fp);
    gb_law *L = NULL;
    if (rc == GB_OK && n < 2)
        gb_error_set(GB_EDATA, "%s: %zu point%s: a law needs at least 2 (time_s,%s lines)", path,
                     n, n == 1 ? "" : "s", kind == GB_LAW_SPEED ? "rpm" : "torque_Nm");
    else if (rc == GB_OK && (L = gb_law_from_points(kind, t, v, n)) == NULL)
        gb_error_prefix("%s: ", path);
    free(t);
    free(v);
    return L;
}

gb_law *gb_law_create(gb_law_kind kind, const char *spec)
{
    if ((kind != GB_LAW_SPEED && kind != GB_LAW_TORQUE) || spec == NULL || spec[0] == '\0') {
        gb_error_set(GB_EINVAL, "no law given (ramp:V0:V1:SECONDS or a CSV file)");
        return NULL;
    }
    if (strncasecmp(spec, "ramp:", 5) == 0)
        return parse_ramp(kind, spec);
    return read_file(kind, spec);
}

int gb_law_check_spec(gb_law_kind kind, const char *spec)
{
    if (spec == NULL || strncasecmp(spec, "ramp:", 5) != 0)
        return GB_OK;
    gb_law *L = parse_ramp(kind, spec);
    if (L == NULL)
        return gb_error_code();
    gb_law_destroy(L);
    return GB_OK;
}

void gb_law_destroy(gb_law *L)
{
    if (L == NULL)
        return;
    free(L->t);
    free(L->v);
    free(L->cum);
    free(L);
}

/* the segment [t[i], t[i+1]) holding t, for t inside (binary search) */
static size_t segment(const gb_law *L, double t)
{
    size_t lo = 0, hi = L->n - 1;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (L->t[mid] <= t)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

double gb_law_value(const gb_law *L, double t)
{
    if (!(t > L->t[0]))
        return L->v[0];
    if (!(t < L->t[L->n - 1]))
        return L->v[L->n - 1];
    size_t i = segment(L, t);
    double s = (L->v[i + 1] - L->v[i]) / (L->t[i + 1] - L->t[i]);
    return L->v[i] + s * (t - L->t[i]);
}

double gb_law_slope(const gb_law *L, double t)
{
    if (!(t >= L->t[0]) || !(t < L->t[L->n - 1]))
        return 0.0;
    size_t i = segment(L, t);
    return (L->v[i + 1] - L->v[i]) / (L->t[i + 1] - L->t[i]);
}

/* the integral of the law from t[0] to t (negative before t[0]) */
static double antiderivative(const gb_law *L, double t)
{
    const size_t n = L->n;
    if (!(t > L->t[0]))
        return L->v[0] * (t - L->t[0]);
    if (!(t < L->t[n - 1]))
        return L->cum[n - 1] + L->v[n - 1] * (t - L->t[n - 1]);
    size_t i = segment(L, t);
    double h = t - L->t[i];
    double s = (L->v[i + 1] - L->v[i]) / (L->t[i + 1] - L->t[i]);
    return L->cum[i] + L->v[i] * h + 0.5 * s * h * h;
}

double gb_law_integral(const gb_law *L, double t0, double t1)
{
    return antiderivative(L, t1) - antiderivative(L, t0);
}

size_t gb_law_points(const gb_law *L, const double **t, const double **v)
{
    if (t) *t = L->t;
    if (v) *v = L->v;
    return L->n;
}

gb_law_kind gb_law_get_kind(const gb_law *L)
{
    return L->kind;
}
