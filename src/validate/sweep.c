/* Parameter sweeps of the LP model (paper section 5.3, Table 9, Figs. 28-29): a
 * Cartesian grid of parameter values over a base parameter set, or a sampled design over
 * parameters with distributions (docs/uncertainty.md: Latin hypercube, Saltelli's
 * design, drawn by src/validate/sample.c), run point by point in parallel (OpenMP)
 * through gb_contributions, split into shards for a cluster's job array
 * ((k mod N) + 1), read back from sweep.json and merged so that the shards of a grid
 * join into the unsharded result bit for bit. The writers of sweep.json, sweep.csv
 * and sweep.html are the report layer's (src/report/sweep_results.c, sweep_report.c). */
#include "gearbench/insights.h"

#include "gearbench/error.h"

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct sweep_axis {
    char *key;
    char **values;
    size_t n;
} sweep_axis;

typedef struct sweep_factor {
    char *key;
    gb_dist dist;
} sweep_factor;

struct gb_sweep {
    gb_params base;
    size_t n_axes;
    sweep_axis axis[GB_SWEEP_MAX_AXES];
    /* a sampled design (docs/uncertainty.md): no axes; `values` holds rows x n_factors
     * values in file units, drawn again whenever a factor is added */
    gb_sweep_design design;
    size_t samples, rows, n_factors;
    uint64_t seed;
    sweep_factor factor[GB_SWEEP_MAX_FACTORS];
    double *values;
};

struct gb_sweep_result {
    gb_sweep *grid;
    gb_contrib_options analysis;
    size_t shard, shards;
    size_t n;
    gb_sweep_point *points;
};

/* ---- the grid ---------------------------------------------------------------------- */

gb_sweep *gb_sweep_create(const gb_params *base)
{
    if (base == NULL) {
        gb_error_set(GB_EINVAL, "sweep: no base parameters");
        return NULL;
    }
    gb_sweep *s = calloc(1, sizeof *s);
    if (s == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->base = *base;
    return s;
}

static void axis_free(sweep_axis *a)
{
    if (a->values != NULL)
        for (size_t i = 0; i < a->n; i++)
            free(a->values[i]);
    free(a->values);
    free(a->key);
    memset(a, 0, sizeof *a);
}

void gb_sweep_destroy(gb_sweep *s)
{
    if (s == NULL)
        return;
    for (size_t a = 0; a < s->n_axes; a++)
        axis_free(&s->axis[a]);
    for (size_t j = 0; j < s->n_factors; j++)
        free(s->factor[j].key);
    free(s->values);
    free(s);
}

/* A copy of s[0, n) without surrounding blanks; NULL when out of memory. */
static char *trimmed_copy(const char *s, size_t n)
{
    while (n > 0 && (*s == ' ' || *s == '\t')) {
        s++;
        n--;
    }
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\n' || s[n - 1] == '\r'))
        n--;
    char *out = malloc(n + 1);
    if (out != NULL) {
        memcpy(out, s, n);
        out[n] = '\0';
    }
    return out;
}

/* gb_params_set(p, "key=value") without a size limit of our own. */
static int apply_value(gb_params *p, const char *key, const char *value)
{
    size_t len = strlen(key) + strlen(value) + 2;
    char *buf = malloc(len);
    if (buf == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    snprintf(buf, len, "%s=%s", key, value);
    int rc = gb_params_set(p, buf);
    free(buf);
    return rc;
}

/* The same for a number, written with %.17g (strtod gives it back exactly). */
static int apply_number(gb_params *p, const char *key, double v)
{
    char num[40];
    snprintf(num, sizeof num, "%.17g", v);
    return apply_value(p, key, num);
}

int gb_sweep_add_axis_values(gb_sweep *s, const char *key, const char *const *values, size_t n)
{
    if (s == NULL || key == NULL || (values == NULL && n > 0))
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    if (n == 0)
        return gb_error_set(GB_EINVAL, "--vary %s: no values", key);
    if (s->design != GB_SWEEP_GRID)
        return gb_error_set(GB_EINVAL, "--vary %s: a sampled design (--sample) takes --dist, "
                            "not --vary", key);
    if (s->n_axes >= GB_SWEEP_MAX_AXES)
        return gb_error_set(GB_EINVAL, "--vary %s: at most %d parameters can be varied", key,
                            GB_SWEEP_MAX_AXES);
    size_t total = gb_sweep_point_count(s);
    if (n > GB_SWEEP_MAX_POINTS / total)
        return gb_error_set(GB_EINVAL, "--vary %s: the grid would exceed %d points", key,
                            GB_SWEEP_MAX_POINTS);
    sweep_axis a = {0};
    a.key = trimmed_copy(key, strlen(key));
    a.values = calloc(n, sizeof *a.values);
    if (a.key == NULL || a.values == NULL) {
        axis_free(&a);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    a.n = n;
    int rc = GB_OK;
    if (a.key[0] == '\0') {
        rc = gb_error_set(GB_EINVAL, "--vary: empty parameter name");
        goto fail;
    }
    for (size_t i = 0; i < s->n_axes; i++)
        if (strcmp(s->axis[i].key, a.key) == 0) {
            rc = gb_error_set(GB_EINVAL, "--vary %s: the parameter is varied twice", a.key);
            goto fail;
        }
    for (size_t i = 0; i < n; i++) {
        if (values[i] == NULL) {
            rc = gb_error_set(GB_EINVAL, "--vary %s: NULL value", a.key);
            goto fail;
        }
        if ((a.values[i] = trimmed_copy(values[i], strlen(values[i]))) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto fail;
        }
        if (a.values[i][0] == '\0') {
            rc = gb_error_set(GB_EINVAL, "--vary %s: empty value (item %zu)", a.key, i + 1);
            goto fail;
        }
        /* Unknown key and bad value are found now, not half-way through a grid. */
        gb_params trial = s->base;
        if ((rc = apply_value(&trial, a.key, a.values[i])) != GB_OK ||
            (rc = gb_params_validate(&trial)) != GB_OK) {
            gb_error_prefix("--vary %s=%s: ", a.key, a.values[i]);
            goto fail;
        }
        for (size_t j = 0; j < i; j++)
            if (strcmp(a.values[j], a.values[i]) == 0) {
                rc = gb_error_set(GB_EINVAL, "--vary %s: value '%s' is listed twice", a.key,
                                  a.values[i]);
                goto fail;
            }
    }
    s->axis[s->n_axes++] = a;
    return GB_OK;
fail:
    axis_free(&a);
    return rc;
}

int gb_sweep_add_axis(gb_sweep *s, const char *spec)
{
    if (s == NULL || spec == NULL)
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    const char *eq = strchr(spec, '=');
    if (eq == NULL)
        return gb_error_set(GB_EINVAL, "--vary: '%s' is not 'section.key=v1,v2,...'", spec);
    char *key = trimmed_copy(spec, (size_t)(eq - spec));
    if (key == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    const char *list = eq + 1;
    size_t cap = 1;
    for (const char *p = list; *p; p++)
        cap += *p == ',';
    char **items = calloc(cap, sizeof *items);
    int rc = GB_OK;
    size_t n = 0;
    if (items == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    for (const char *start = list;;) {
        const char *comma = strchr(start, ',');
        size_t len = comma != NULL ? (size_t)(comma - start) : strlen(start);
        if ((items[n] = trimmed_copy(start, len)) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        n++;
        if (comma == NULL)
            break;
        start = comma + 1;
    }
    if (n == 1 && items[0][0] == '\0')
        rc = gb_error_set(GB_EINVAL, "--vary %s: no values", key);
    else
        rc = gb_sweep_add_axis_values(s, key, (const char *const *)items, n);
done:
    if (items != NULL)
        for (size_t i = 0; i < n; i++)
            free(items[i]);
    free(items);
    free(key);
    return rc;
}

const gb_params *gb_sweep_base(const gb_sweep *s)
{
    return s != NULL ? &s->base : NULL;
}

size_t gb_sweep_axis_count(const gb_sweep *s)
{
    return s != NULL ? s->n_axes : 0;
}

const char *gb_sweep_axis_key(const gb_sweep *s, size_t axis)
{
    return s != NULL && axis < s->n_axes ? s->axis[axis].key : NULL;
}

size_t gb_sweep_axis_length(const gb_sweep *s, size_t axis)
{
    return s != NULL && axis < s->n_axes ? s->axis[axis].n : 0;
}

const char *gb_sweep_axis_value(const gb_sweep *s, size_t axis, size_t i)
{
    if (s == NULL || axis >= s->n_axes || i >= s->axis[axis].n)
        return NULL;
    return s->axis[axis].values[i];
}

size_t gb_sweep_point_count(const gb_sweep *s)
{
    if (s == NULL)
        return 0;
    if (s->design != GB_SWEEP_GRID)
        return s->rows;
    size_t n = 1;
    for (size_t a = 0; a < s->n_axes; a++)
        n *= s->axis[a].n; /* bounded by GB_SWEEP_MAX_POINTS when the axis was added */
    return n;
}

int gb_sweep_point_indices(const gb_sweep *s, size_t k, size_t *idx)
{
    if (s == NULL || (idx == NULL && s->n_axes > 0))
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    if (k >= gb_sweep_point_count(s))
        return gb_error_set(GB_EINVAL, "sweep: point %zu is not in the grid of %zu", k,
                            gb_sweep_point_count(s));
    /* a sampled design has no axes: nothing to fill */
    for (size_t a = s->n_axes; a-- > 0;) {
        idx[a] = k % s->axis[a].n;
        k /= s->axis[a].n;
    }
    return GB_OK;
}

int gb_sweep_point_params(const gb_sweep *s, size_t k, gb_params *out)
{
    size_t idx[GB_SWEEP_MAX_AXES];
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    int rc = gb_sweep_point_indices(s, k, idx);
    if (rc != GB_OK)
        return rc;
    *out = s->base;
    for (size_t a = 0; a < s->n_axes; a++)
        if ((rc = apply_value(out, s->axis[a].key, s->axis[a].values[idx[a]])) != GB_OK)
            return rc;
    for (size_t j = 0; j < s->n_factors; j++)
        if ((rc = apply_number(out, s->factor[j].key, s->values[k * s->n_factors + j])) != GB_OK)
            return rc;
    return GB_OK;
}

int gb_sweep_shard_contains(size_t k, size_t shard, size_t n_shards)
{
    if (shard == 0 || shard > n_shards)
        return 0;
    return k % n_shards + 1 == shard;
}

/* ---- sampled designs (docs/uncertainty.md) ------------------------------------------ */

/* The current error message, copied: gb_error_set must not format from its own buffer. */
static const char *last_message(void)
{
    static _Thread_local char copy[512];
    snprintf(copy, sizeof copy, "%s", gb_error_message());
    return copy;
}

gb_sweep *gb_sweep_create_sampled(const gb_params *base, gb_sweep_design design, size_t n,
                                  uint64_t seed)
{
    if (design != GB_SWEEP_LHS && design != GB_SWEEP_SALTELLI) {
        gb_error_set(GB_EINVAL, "sweep: design %d is not a sampled design", (int)design);
        return NULL;
    }
    if (n < GB_SWEEP_MIN_SAMPLES) {
        gb_error_set(GB_EINVAL, "--sample %zu: at least %d samples (a variance and 5/95 %% bands "
                     "need more points than that)", n, GB_SWEEP_MIN_SAMPLES);
        return NULL;
    }
    if (n > GB_SWEEP_MAX_POINTS) {
        gb_error_set(GB_EINVAL, "--sample %zu: at most %d points", n, GB_SWEEP_MAX_POINTS);
        return NULL;
    }
    if (seed > (uint64_t)INT64_MAX) {
        gb_error_set(GB_EINVAL, "--seed %llu: at most %lld", (unsigned long long)seed,
                     (long long)INT64_MAX);
        return NULL;
    }
    gb_sweep *s = gb_sweep_create(base);
    if (s == NULL)
        return NULL;
    s->design = design;
    s->samples = n;
    s->seed = seed;
    return s;
}

/* Rows of the design over d factors: n, or n (d + 2); 0 on overflow. */
static size_t design_rows(const gb_sweep *s, size_t d)
{
    return s->design == GB_SWEEP_LHS ? s->samples : gb_saltelli_rows(s->samples, d);
}

/* Draw the design over the current factors into s->values (rows x d, file units). */
static int draw_design(gb_sweep *s)
{
    size_t d = s->n_factors, rows = design_rows(s, d);
    double *u = malloc(rows * d * sizeof *u);
    if (u == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = s->design == GB_SWEEP_LHS ? gb_lhs(rows, d, s->seed, u)
                                       : gb_saltelli_design(s->samples, d, s->seed, u);
    if (rc != GB_OK) {
        free(u);
        return rc;
    }
    for (size_t k = 0; k < rows; k++)
        for (size_t j = 0; j < d; j++)
            u[k * d + j] = gb_dist_quantile(&s->factor[j].dist, u[k * d + j]);
    free(s->values);
    s->values = u;
    s->rows = rows;
    return GB_OK;
}

/* The factor's distribution against the key: a numeric range holding its support, and
 * values the base takes (a real-valued key). `spec` names it in messages. */
static int check_factor(const gb_sweep *s, const char *key, const gb_dist *d, const char *spec)
{
    double lo, hi, slo, shi;
    const char *unit;
    int rc = gb_params_range(key, &lo, &hi, &unit);
    if (rc == GB_EINVAL)
        return gb_error_set(GB_EINVAL, "--dist %s: %s has no numeric range (a choice or a path): "
                            "it cannot take a distribution", spec, key);
    if (rc != GB_OK) {
        gb_error_prefix("--dist %s: ", spec);
        return rc;
    }
    gb_dist_support(d, &slo, &shi);
    const char *which[2] = {d->kind == GB_DIST_NORMAL ? "MEAN - 6 SD" : "LO",
                            d->kind == GB_DIST_NORMAL ? "MEAN + 6 SD" : "HI"};
    double ends[2] = {slo, shi};
    for (int e = 0; e < 2; e++)
        if (gb_params_check_value(key, ends[e]) != GB_OK)
            return gb_error_set(GB_EINVAL, "--dist %s reaches %.6g at %s, outside the physical "
                                "range of the parameter: %s%s", spec, ends[e], which[e],
                                last_message(),
                                d->kind == GB_DIST_NORMAL ? " (normals are truncated at 6 SD: "
                                "narrow SD, or give uniform:LO:HI)" : "");
    /* a value in the middle of the support that is not an integer, applied to the
     * base: an integer key and a base that refuses the value show up here */
    double mid = slo + (shi - slo) * 0.4142135623730951;
    gb_params trial = s->base;
    if ((rc = apply_number(&trial, key, mid)) != GB_OK ||
        (rc = gb_params_validate(&trial)) != GB_OK)
        return gb_error_set(GB_EINVAL, "--dist %s: the parameter does not take %.17g: %s "
                            "(a distribution needs a real-valued parameter)", spec, mid,
                            last_message());
    for (int e = 0; e < 2; e++) {
        trial = s->base;
        if ((rc = apply_number(&trial, key, ends[e])) != GB_OK ||
            (rc = gb_params_validate(&trial)) != GB_OK)
            return gb_error_set(GB_EINVAL, "--dist %s: at %s = %.6g the parameters are refused: "
                                "%s", spec, which[e], ends[e], last_message());
    }
    return GB_OK;
}

int gb_sweep_add_factor_dist(gb_sweep *s, const char *key, const gb_dist *d)
{
    if (s == NULL || key == NULL || d == NULL)
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    char spec[GB_PATH_MAX], dist[96];
    if (gb_dist_format(d, dist, sizeof dist) != GB_OK)
        return gb_error_set(GB_EINVAL, "--dist %s: not a valid distribution", key);
    snprintf(spec, sizeof spec, "%s=%s", key, dist);
    if (s->design == GB_SWEEP_GRID)
        return gb_error_set(GB_EINVAL, "--dist %s: a grid sweep (--vary) takes no "
                            "distributions: give --sample N", spec);
    if (s->n_factors >= GB_SWEEP_MAX_FACTORS)
        return gb_error_set(GB_EINVAL, "--dist %s: at most %d parameters can be sampled", spec,
                            GB_SWEEP_MAX_FACTORS);
    size_t rows = design_rows(s, s->n_factors + 1);
    if (rows == 0 || rows > GB_SWEEP_MAX_POINTS)
        return gb_error_set(GB_EINVAL, "--dist %s: the design would exceed %d points (%zu "
                            "samples x (%zu + 2) for Sobol' indices)", spec, GB_SWEEP_MAX_POINTS,
                            s->samples, s->n_factors + 1);
    char *k = trimmed_copy(key, strlen(key));
    if (k == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = GB_OK;
    if (k[0] == '\0')
        rc = gb_error_set(GB_EINVAL, "--dist: empty parameter name");
    for (size_t j = 0; j < s->n_factors && rc == GB_OK; j++)
        if (strcmp(s->factor[j].key, k) == 0)
            rc = gb_error_set(GB_EINVAL, "--dist %s: the parameter is sampled twice", k);
    if (rc == GB_OK)
        rc = check_factor(s, k, d, spec);
    if (rc != GB_OK) {
        free(k);
        return rc;
    }
    s->factor[s->n_factors].key = k;
    s->factor[s->n_factors].dist = *d;
    s->n_factors++;
    if ((rc = draw_design(s)) != GB_OK) {
        free(s->factor[--s->n_factors].key);
        s->factor[s->n_factors].key = NULL;
    }
    return rc;
}

int gb_sweep_add_factor(gb_sweep *s, const char *spec)
{
    if (s == NULL || spec == NULL)
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    const char *eq = strchr(spec, '=');
    if (eq == NULL)
        return gb_error_set(GB_EINVAL, "--dist: '%s' is not 'section.key=normal:MEAN:SD' or "
                            "'section.key=uniform:LO:HI'", spec);
    char *key = trimmed_copy(spec, (size_t)(eq - spec));
    if (key == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    gb_dist d;
    int rc = gb_dist_parse(eq + 1, &d);
    if (rc != GB_OK)
        gb_error_prefix("--dist %s: ", key);
    else
        rc = gb_sweep_add_factor_dist(s, key, &d);
    free(key);
    return rc;
}

gb_sweep_design gb_sweep_design_kind(const gb_sweep *s)
{
    return s != NULL ? s->design : GB_SWEEP_GRID;
}

size_t gb_sweep_samples(const gb_sweep *s)
{
    return s != NULL ? s->samples : 0;
}

uint64_t gb_sweep_seed(const gb_sweep *s)
{
    return s != NULL ? s->seed : 0;
}

size_t gb_sweep_factor_count(const gb_sweep *s)
{
    return s != NULL ? s->n_factors : 0;
}

const char *gb_sweep_factor_key(const gb_sweep *s, size_t j)
{
    return s != NULL && j < s->n_factors ? s->factor[j].key : NULL;
}

const gb_dist *gb_sweep_factor_dist(const gb_sweep *s, size_t j)
{
    return s != NULL && j < s->n_factors ? &s->factor[j].dist : NULL;
}

double gb_sweep_point_value(const gb_sweep *s, size_t k, size_t j)
{
    if (s == NULL || j >= s->n_factors || k >= s->rows || s->values == NULL)
        return NAN;
    return s->values[k * s->n_factors + j];
}

size_t gb_sweep_param_count(const gb_sweep *s)
{
    return s == NULL ? 0 : s->design == GB_SWEEP_GRID ? s->n_axes : s->n_factors;
}

const char *gb_sweep_param_key(const gb_sweep *s, size_t j)
{
    return s == NULL ? NULL : s->design == GB_SWEEP_GRID ? gb_sweep_axis_key(s, j)
                                                          : gb_sweep_factor_key(s, j);
}

int gb_sweep_point_value_text(const gb_sweep *s, size_t k, size_t j, char *buf, size_t n)
{
    if (s == NULL || buf == NULL || n == 0 || j >= gb_sweep_param_count(s) ||
        k >= gb_sweep_point_count(s))
        return gb_error_set(GB_EINVAL, "sweep: no parameter %zu at point %zu", j, k);
    int w;
    if (s->design == GB_SWEEP_GRID) {
        size_t idx[GB_SWEEP_MAX_AXES];
        if (gb_sweep_point_indices(s, k, idx) != GB_OK)
            return gb_error_code();
        w = snprintf(buf, n, "%s", s->axis[j].values[idx[j]]);
    } else {
        w = snprintf(buf, n, "%.17g", s->values[k * s->n_factors + j]);
    }
    if (w < 0 || (size_t)w >= n)
        return gb_error_set(GB_EINVAL, "sweep: buffer too small");
    return GB_OK;
}

void gb_sweep_options_init(gb_sweep_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    gb_contrib_options_init(&opt->analysis);
    opt->jobs = 1;
    opt->shard = 1;
    opt->shards = 1;
}

/* A deep copy of the grid (a result owns its own). */
static gb_sweep *sweep_copy(const gb_sweep *s)
{
    gb_sweep *c = gb_sweep_create(&s->base);
    if (c == NULL)
        return NULL;
    if (s->design != GB_SWEEP_GRID) {
        c->design = s->design;
        c->samples = s->samples;
        c->seed = s->seed;
        c->rows = s->rows;
        for (size_t j = 0; j < s->n_factors; j++) {
            c->factor[j].dist = s->factor[j].dist;
            c->n_factors = j + 1;
            if ((c->factor[j].key = strdup(s->factor[j].key)) == NULL)
                goto fail;
        }
        if (s->values != NULL) {
            size_t bytes = s->rows * s->n_factors * sizeof *c->values;
            if ((c->values = malloc(bytes > 0 ? bytes : 1)) == NULL)
                goto fail;
            memcpy(c->values, s->values, bytes);
        }
    }
    for (size_t a = 0; a < s->n_axes; a++) {
        sweep_axis *d = &c->axis[a];
        d->key = strdup(s->axis[a].key);
        d->values = calloc(s->axis[a].n, sizeof *d->values);
        c->n_axes = a + 1;
        if (d->key == NULL || d->values == NULL)
            goto fail;
        d->n = s->axis[a].n;
        for (size_t i = 0; i < d->n; i++)
            if ((d->values[i] = strdup(s->axis[a].values[i])) == NULL)
                goto fail;
    }
    return c;
fail:
    gb_sweep_destroy(c);
    gb_error_set(GB_ENOMEM, "out of memory");
    return NULL;
}

/* "friction.mu=0.05, operation.worm_speed_rpm=1800" for messages. */
static void point_label(const gb_sweep *s, size_t k, char *buf, size_t n)
{
    size_t idx[GB_SWEEP_MAX_AXES];
    buf[0] = '\0';
    if (gb_sweep_point_indices(s, k, idx) != GB_OK)
        return;
    size_t used = 0;
    for (size_t a = 0; a < s->n_axes && used < n; a++) {
        int w = snprintf(buf + used, n - used, "%s%s=%s", a ? ", " : "", s->axis[a].key,
                         s->axis[a].values[idx[a]]);
        if (w < 0)
            return;
        used += (size_t)w;
    }
    for (size_t j = 0; j < s->n_factors && used < n; j++) {
        int w = snprintf(buf + used, n - used, "%s%s=%.6g", j ? ", " : "", s->factor[j].key,
                         s->values[k * s->n_factors + j]);
        if (w < 0)
            return;
        used += (size_t)w;
    }
    if (s->n_axes == 0 && s->n_factors == 0)
        snprintf(buf, n, "base");
}

/* ---- running ----------------------------------------------------------------------- */

static gb_sweep_result *result_new(const gb_sweep *grid, const gb_contrib_options *analysis,
                                   size_t shard, size_t shards, size_t n)
{
    gb_sweep_result *r = calloc(1, sizeof *r);
    if (r == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    r->grid = sweep_copy(grid);
    r->points = calloc(n > 0 ? n : 1, sizeof *r->points);
    if (r->grid == NULL || r->points == NULL) {
        gb_sweep_result_destroy(r);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    r->analysis = *analysis;
    r->shard = shard;
    r->shards = shards;
    r->n = n;
    return r;
}

void gb_sweep_result_destroy(gb_sweep_result *r)
{
    if (r == NULL)
        return;
    gb_sweep_destroy(r->grid);
    free(r->points);
    free(r);
}

/* One point from start to end, on the calling thread. The chain plans FFTW, which is
 * not thread-safe, so analyses take turns; the simulations (the cost) overlap. */
static void run_point(const gb_sweep *s, const gb_contrib_options *analysis, gb_sweep_point *pt)
{
    gb_params p;
    gb_recording *rec = NULL;
    int rc = gb_sweep_point_params(s, pt->index, &p);
    if (rc == GB_OK)
        rc = gb_contributions_simulate(&p, &rec, NULL, NULL);
    if (rc == GB_OK)
        rc = gb_contributions_analyse(rec, analysis, &pt->result);
    gb_recording_destroy(rec);
    pt->status = rc;
    if (rc != GB_OK) {
        snprintf(pt->message, sizeof pt->message, "%s", gb_error_message());
        memset(&pt->result, 0, sizeof pt->result);
    } else {
        pt->message[0] = '\0';
    }
}

static int same_grid_as(const gb_sweep_result *a, const gb_sweep_result *b, const char *who);

/* After a point ran (inside the critical section): the checkpoint of the points done
 * (a view sharing r's grid), then the injected stop. GB_OK to go on. */
static int after_point(const gb_sweep_result *r, const unsigned char *have, gb_sweep_point *view,
                       const gb_sweep_options *o, const size_t *ran)
{
    if (o->checkpoint != NULL) {
        gb_sweep_result part = *r;
        part.n = 0;
        part.points = view;
        for (size_t i = 0; i < r->n; i++)
            if (have[i])
                view[part.n++] = r->points[i];
        gb_error_clear();
        if (o->checkpoint(&part, o->checkpoint_user) != 0)
            return gb_error_code() != GB_OK ? gb_error_code()
                                            : gb_error_set(GB_EIO, "sweep: the checkpoint failed");
    }
    if (o->stop_after > 0 && *ran >= o->stop_after)
        return gb_error_set(GB_EINVAL, "sweep stopped after %zu points (stop_after): resume it "
                            "with --resume", *ran);
    return GB_OK;
}

/* The checkpoint's points (o->resume) into r: the same grid and shard, each point one
 * of the shard's; have[i] marks those kept, *done counts them. */
static int resume_points(gb_sweep_result *r, const gb_sweep_options *o, unsigned char *have,
                         size_t *done)
{
    const size_t n = r->n;
    int rc = same_grid_as(r, o->resume, "the checkpoint");
    if (rc == GB_OK && (o->resume->shard != o->shard || o->resume->shards != o->shards))
        rc = gb_error_set(GB_EDATA, "the checkpoint is shard %zu/%zu, not %zu/%zu (--shard)",
                          o->resume->shard, o->resume->shards, o->shard, o->shards);
    for (size_t j = 0, i = 0; rc == GB_OK && j < o->resume->n; j++) {
        const gb_sweep_point *q = &o->resume->points[j];
        while (i < n && r->points[i].index < q->index)
            i++;
        if (i == n || r->points[i].index != q->index)
            rc = gb_error_set(GB_EDATA, "the checkpoint holds point %zu, which is not in shard "
                              "%zu/%zu of this grid", q->index, o->shard, o->shards);
        else if (!have[i]) {
            r->points[i] = *q;
            have[i] = 1;
            (*done)++;
        }
    }
    return rc;
}

/* The points not in have[] yet over several ranks (o->distributor, docs/mpi.md): rank 0's
 * resumed points and have[] to every rank, then rounds of size x jobs points, each rank a
 * block of the round over its threads, the round gathered to every rank in slot order;
 * after each round the checkpoint and progress (where set: rank 0) and the ranks' agreement
 * to go on. Each point is run by run_point on one thread, as in the serial loop, so the
 * result does not depend on the ranks. 1 when stopped (*failed the agreed error), else 0. */
static int run_rounds(gb_sweep_result *r, const gb_sweep_options *o, int jobs, unsigned char *have,
                      gb_sweep_point *view, size_t *done, gb_progress_fn progress, void *user,
                      int *failed_out)
{
    const gb_distributor *d = o->distributor;
    const size_t n = r->n, R = (size_t)d->size, round = R * (size_t)jobs;
    size_t *counts = calloc(R, sizeof *counts), *pending = malloc((n > 0 ? n : 1) * sizeof *pending);
    gb_sweep_point *buf = calloc(round, sizeof *buf);
    if (counts == NULL || pending == NULL || buf == NULL) {
        free(counts);
        free(pending);
        free(buf);
        d->abort(d->ctx, gb_exit_code(GB_ENOMEM));   /* the others wait in the gather */
        *failed_out = gb_error_set(GB_ENOMEM, "out of memory");
        return 1;
    }
    counts[0] = n;   /* rank 0's block: everything, the others' empty */
    int e = d->allgather(d->ctx, r->points, sizeof *r->points, counts);
    if (e == GB_OK)
        e = d->allgather(d->ctx, have, 1, counts);
    size_t m = 0, ran = 0;
    *done = 0;
    for (size_t i = 0; i < n; i++) {
        if (have[i])
            (*done)++;
        else
            pending[m++] = i;
    }
    if (e == GB_OK && progress != NULL && progress(n > 0 ? (double)*done / (double)n : 0.0, user))
        e = gb_error_set(GB_ECANCELLED, "cancelled");
    if (e == GB_OK || e == GB_ECANCELLED)
        e = gb_distributor_agree(d, e);
    for (size_t start = 0; start < m && e == GB_OK; start += round) {
        const size_t k = m - start < round ? m - start : round;
        size_t first = 0;
        gb_distributor_blocks(d, k, counts, &first);
        const long mine = (long)counts[d->rank];
#pragma omp parallel for schedule(dynamic, 1) num_threads(jobs) if (jobs > 1 && mine > 1)
        for (long j = 0; j < mine; j++) {
            gb_sweep_point *pt = &buf[first + (size_t)j];
            pt->index = r->points[pending[start + first + (size_t)j]].index;
            run_point(r->grid, &r->analysis, pt);
        }
        if ((e = d->allgather(d->ctx, buf, sizeof *buf, counts)) != GB_OK)
            break;
        for (size_t j = 0; j < k; j++) {
            r->points[pending[start + j]] = buf[j];
            have[pending[start + j]] = 1;
        }
        *done += k;
        ran += k;
        e = after_point(r, have, view, o, &ran);
        if (e == GB_OK && progress != NULL && progress((double)*done / (double)n, user))
            e = gb_error_set(GB_ECANCELLED, "cancelled");
        e = gb_distributor_agree(d, e);
    }
    free(counts);
    free(pending);
    free(buf);
    *failed_out = e;
    return e != GB_OK;
}

/* Every point not in have[] yet, in parallel over `jobs` threads (one: in order), a
 * checkpoint after each and the progress; 1 when stopped (*failed the error, GB_OK
 * for a cancel), else 0. */
static int run_points(gb_sweep_result *r, const gb_sweep_options *o, int jobs, unsigned char *have,
                      gb_sweep_point *view, size_t *done, gb_progress_fn progress, void *user,
                      int *failed_out)
{
    const size_t n = r->n;
    size_t ran = 0;
    int cancelled = 0, failed = GB_OK;
    if (o->distributor != NULL && o->distributor->size > 1)
        return run_rounds(r, o, jobs, have, view, done, progress, user, failed_out);
    if (progress != NULL && progress(n > 0 ? (double)*done / (double)n : 0.0, user))
        cancelled = 1;
    if (jobs > 1 && n > 1) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(jobs)
        for (size_t i = 0; i < n; i++) {
            int stop;
#pragma omp atomic read
            stop = cancelled;
            if (stop || have[i])
                continue;
            run_point(r->grid, &r->analysis, &r->points[i]);
#pragma omp critical(gb_insights_progress)
            {
                have[i] = 1;
                (*done)++;
                ran++;
                int e = cancelled ? GB_OK : after_point(r, have, view, o, &ran);
                if (e != GB_OK) {
                    failed = e;
#pragma omp atomic write
                    cancelled = 1;
                }
                if (progress != NULL && !cancelled && progress((double)*done / (double)n, user)) {
#pragma omp atomic write
                    cancelled = 1;
                }
            }
        }
    } else {
        for (size_t i = 0; i < n && !cancelled; i++) {
            if (have[i])
                continue;
            run_point(r->grid, &r->analysis, &r->points[i]);
            have[i] = 1;
            (*done)++;
            ran++;
            int e = after_point(r, have, view, o, &ran);
            if (e != GB_OK) {
                failed = e;
                cancelled = 1;
            }
            if (!cancelled && progress != NULL && progress((double)*done / (double)n, user))
                cancelled = 1;
        }
    }
    *failed_out = failed;
    return cancelled;
}

int gb_sweep_run(const gb_sweep *s, const gb_sweep_options *opt, gb_sweep_result **out,
                 gb_progress_fn progress, void *user)
{
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "sweep: no output");
    *out = NULL;
    if (s == NULL)
        return gb_error_set(GB_EINVAL, "sweep: no grid");
    gb_sweep_options o;
    gb_sweep_options_init(&o);
    if (opt != NULL)
        o = *opt;
    if (o.shards < 1 || o.shard < 1 || o.shard > o.shards)
        return gb_error_set(GB_EINVAL, "--shard %zu/%zu: the shard must be in 1..%zu", o.shard,
                            o.shards, o.shards);
    if (o.jobs < 0)
        return gb_error_set(GB_EINVAL, "--jobs %d: not a thread count", o.jobs);
    if (s->design != GB_SWEEP_GRID && s->n_factors == 0)
        return gb_error_set(GB_EINVAL, "--sample: nothing to sample: give --dist "
                            "SECTION.KEY=normal:MEAN:SD or uniform:LO:HI");
    int jobs = o.jobs > 0 ? o.jobs : omp_get_num_procs();
    /* Fail bad analysis options before any simulation. */
    size_t S = o.analysis.samples_per_rev;
    if (S < 4 || S % 2 != 0 || S > (1u << 24))
        return gb_error_set(GB_EINVAL, "samples per revolution must be even and in [4, 2^24], "
                            "not %zu", S);

    size_t total = gb_sweep_point_count(s), n = 0;
    for (size_t k = 0; k < total; k++)
        n += (size_t)gb_sweep_shard_contains(k, o.shard, o.shards);
    gb_sweep_result *r = result_new(s, &o.analysis, o.shard, o.shards, n);
    if (r == NULL)
        return gb_error_code();
    for (size_t k = 0, i = 0; k < total; k++)
        if (gb_sweep_shard_contains(k, o.shard, o.shards))
            r->points[i++].index = k;

    /* resuming: the checkpoint's points stand; the rest run */
    unsigned char *have = calloc(n > 0 ? n : 1, 1);
    gb_sweep_point *view = o.checkpoint != NULL ? calloc(n > 0 ? n : 1, sizeof *view) : NULL;
    if (have == NULL || (o.checkpoint != NULL && view == NULL)) {
        free(have);
        gb_sweep_result_destroy(r);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    size_t done = 0;
    /* with several ranks only rank 0 has the checkpoint: its verdict is all's */
    const int multi = o.distributor != NULL && o.distributor->size > 1;
    if (o.resume != NULL || multi) {
        int rc = o.resume != NULL ? resume_points(r, &o, have, &done) : GB_OK;
        if (multi)
            rc = gb_distributor_agree(o.distributor, rc);
        if (rc != GB_OK) {
            free(have);
            free(view);
            gb_sweep_result_destroy(r);
            return rc;
        }
    }
    int failed = GB_OK;
    int cancelled = run_points(r, &o, jobs, have, view, &done, progress, user, &failed);
    free(have);
    free(view);
    if (cancelled) {
        gb_sweep_result_destroy(r);
        return failed != GB_OK ? failed : gb_error_set(GB_ECANCELLED, "cancelled");
    }
    *out = r;
    return GB_OK;
}

/* ---- accessors ------------------------------------------------------------------------ */

const gb_sweep *gb_sweep_result_grid(const gb_sweep_result *r)
{
    return r != NULL ? r->grid : NULL;
}

void gb_sweep_result_shard(const gb_sweep_result *r, size_t *shard, size_t *shards)
{
    if (shard != NULL)
        *shard = r != NULL ? r->shard : 0;
    if (shards != NULL)
        *shards = r != NULL ? r->shards : 0;
}

const gb_contrib_options *gb_sweep_result_analysis(const gb_sweep_result *r)
{
    return r != NULL ? &r->analysis : NULL;
}

size_t gb_sweep_result_count(const gb_sweep_result *r)
{
    return r != NULL ? r->n : 0;
}

const gb_sweep_point *gb_sweep_result_point(const gb_sweep_result *r, size_t i)
{
    return r != NULL && i < r->n ? &r->points[i] : NULL;
}

int gb_sweep_result_status(const gb_sweep_result *r)
{
    if (r == NULL)
        return gb_error_set(GB_EINVAL, "sweep: no result");
    for (size_t i = 0; i < r->n; i++) {
        const gb_sweep_point *pt = &r->points[i];
        if (pt->status != GB_OK) {
            char label[512];
            point_label(r->grid, pt->index, label, sizeof label);
            return gb_error_set(pt->status, "point %zu (%s): %s", pt->index, label, pt->message);
        }
    }
    return GB_OK;
}

/* ---- reading it back ------------------------------------------------------------------ */

static const char *design_name(gb_sweep_design d)
{
    return d == GB_SWEEP_LHS ? "lhs" : d == GB_SWEEP_SALTELLI ? "saltelli" : "grid";
}

/* A number, or null for a value that was not finite. */
static int get_num(const json_t *o, const char *key, double *out, const char *where)
{
    const json_t *v = json_object_get(o, key);
    if (v != NULL && json_is_null(v)) {
        *out = NAN;
        return GB_OK;
    }
    if (v == NULL || !json_is_number(v))
        return gb_error_set(GB_EDATA, "%s: '%s' is missing or not a number", where, key);
    *out = json_number_value(v);
    return GB_OK;
}

static int get_size(const json_t *o, const char *key, size_t *out, const char *where)
{
    const json_t *v = json_object_get(o, key);
    if (v == NULL || !json_is_integer(v) || json_integer_value(v) < 0)
        return gb_error_set(GB_EDATA, "%s: '%s' is missing or not a non-negative integer",
                            where, key);
    *out = (size_t)json_integer_value(v);
    return GB_OK;
}

static int contributions_from_json(const json_t *doc, gb_contributions *c, const char *where)
{
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++)
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                const json_t *body = json_object_get(doc, gb_contrib_body_name(b));
                const json_t *dir = body ? json_object_get(body, gb_contrib_dir_name(d)) : NULL;
                const json_t *o = dir ? json_object_get(dir, gb_contrib_kind_name(k)) : NULL;
                const json_t *h = o ? json_object_get(o, "harmonic") : NULL;
                if (!json_is_object(o) || !json_is_array(h) ||
                    json_array_size(h) != GB_CONTRIB_HARMONICS)
                    return gb_error_set(GB_EDATA, "%s: contributions.%s.%s.%s is missing or "
                                        "malformed", where, gb_contrib_body_name(b),
                                        gb_contrib_dir_name(d), gb_contrib_kind_name(k));
                gb_contrib_value *v = &c->value[b][d][k];
                if (get_num(o, "mean", &v->mean, where) != GB_OK ||
                    get_num(o, "harmonics", &v->harmonics, where) != GB_OK)
                    return GB_EDATA;
                for (int j = 0; j < GB_CONTRIB_HARMONICS; j++) {
                    const json_t *e = json_array_get(h, (size_t)j);
                    if (json_is_null(e))
                        v->harmonic[j] = NAN;
                    else if (json_is_number(e))
                        v->harmonic[j] = json_number_value(e);
                    else
                        return gb_error_set(GB_EDATA, "%s: a harmonic is not a number", where);
                }
            }
    return GB_OK;
}

static int point_from_json(const json_t *o, const gb_sweep *g, gb_sweep_point *pt, size_t i)
{
    char where[64];
    snprintf(where, sizeof where, "points[%zu]", i);
    if (!json_is_object(o))
        return gb_error_set(GB_EDATA, "%s is not an object", where);
    if (get_size(o, "index", &pt->index, where) != GB_OK)
        return GB_EDATA;
    if (pt->index >= gb_sweep_point_count(g))
        return gb_error_set(GB_EDATA, "%s: index %zu is not in the grid of %zu points", where,
                            pt->index, gb_sweep_point_count(g));
    const char *status = json_string_value(json_object_get(o, "status"));
    if (status != NULL && strcmp(status, "error") == 0) {
        const json_t *code = json_object_get(o, "code");
        const char *msg = json_string_value(json_object_get(o, "error"));
        if (!json_is_integer(code) || json_integer_value(code) >= 0 ||
            json_integer_value(code) < -100 || msg == NULL)
            return gb_error_set(GB_EDATA, "%s: a failed point needs 'code' and 'error'", where);
        pt->status = (int)json_integer_value(code);
        snprintf(pt->message, sizeof pt->message, "%s", msg);
        return GB_OK;
    }
    if (status == NULL || strcmp(status, "ok") != 0)
        return gb_error_set(GB_EDATA, "%s: 'status' is not \"ok\" or \"error\"", where);
    pt->status = GB_OK;
    pt->message[0] = '\0';
    gb_contributions *c = &pt->result;
    const json_t *index = json_object_get(o, "index_tsa"), *mean = json_object_get(o, "bearing_mean");
    if (!json_is_object(index) || !json_is_object(mean))
        return gb_error_set(GB_EDATA, "%s: 'index_tsa' or 'bearing_mean' is missing", where);
    if (get_num(o, "mean_rpm", &c->mean_rpm, where) || get_num(o, "efficiency", &c->efficiency, where) ||
        get_num(o, "power_in_W", &c->power_in_W, where) ||
        get_num(o, "power_out_W", &c->power_out_W, where) ||
        get_size(o, "revolutions", &c->revolutions, where) ||
        get_size(o, "samples_per_rev", &c->samples_per_rev, where) ||
        get_size(o, "mesh_order", &c->mesh_order, where) ||
        get_num(index, "te", &c->te_index, where))
        return GB_EDATA;
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            char key[48];
            gb_contrib_bearing_name(b, d, key, sizeof key);
            if (get_num(index, key, &c->bearing_index[b][d], where) ||
                get_num(mean, key, &c->bearing_mean[b][d], where))
                return GB_EDATA;
        }
    const json_t *contrib = json_object_get(o, "contributions");
    if (!json_is_object(contrib))
        return gb_error_set(GB_EDATA, "%s: 'contributions' is missing", where);
    return contributions_from_json(contrib, c, where);
}

/* The base parameters of a sweep document, every key given as a string. */
static int base_from_json(const json_t *doc, gb_params *base)
{
    gb_params_init(base);
    const json_t *jb = json_object_get(doc, "base");
    if (!json_is_object(jb))
        return gb_error_set(GB_EDATA, "sweep document: 'base' is missing");
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        const char *key = gb_params_key_name(i);
        const char *v = json_string_value(json_object_get(jb, key));
        if (v == NULL)
            return gb_error_set(GB_EDATA, "sweep document: base parameter '%s' is missing", key);
        if (apply_value(base, key, v) != GB_OK)
            return gb_error_set(GB_EDATA, "sweep document: base parameter: %s", gb_error_message());
    }
    return GB_OK;
}

/* The grid axes of a sweep document added to g. */
static int axes_from_json(const json_t *axes, gb_sweep *g)
{
    for (size_t a = 0; a < json_array_size(axes); a++) {
        const json_t *ax = json_array_get(axes, a);
        const char *key = json_string_value(json_object_get(ax, "key"));
        const json_t *vals = json_object_get(ax, "values");
        size_t n = json_array_size(vals);
        if (key == NULL || !json_is_array(vals) || n == 0)
            return gb_error_set(GB_EDATA, "sweep document: grid axis %zu is malformed", a);
        const char **list = calloc(n, sizeof *list);
        if (list == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        int bad = 0;
        for (size_t i = 0; i < n; i++)
            if ((list[i] = json_string_value(json_array_get(vals, i))) == NULL)
                bad = 1;
        int rc = bad ? gb_error_set(GB_EDATA, "sweep document: axis '%s': values are not strings",
                                    key)
                     : gb_sweep_add_axis_values(g, key, list, n);
        free(list);
        if (rc != GB_OK)
            return gb_error_set(GB_EDATA, "sweep document: %s", gb_error_message());
    }
    return GB_OK;
}

/* A sampled design back from its "design" object: drawn again from its seed. */
static int design_from_json(const json_t *jd, const gb_params *base, gb_sweep **out)
{
    *out = NULL;
    const char *kind = json_string_value(json_object_get(jd, "kind"));
    const json_t *factors = json_object_get(jd, "factors");
    size_t n = 0, seed = 0;
    if (!json_is_object(jd) || kind == NULL || !json_is_array(factors) ||
        get_size(jd, "samples", &n, "sweep document: design") != GB_OK ||
        get_size(jd, "seed", &seed, "sweep document: design") != GB_OK)
        return gb_error_set(GB_EDATA, "sweep document: 'design' needs 'kind', 'samples', 'seed' "
                            "and 'factors'");
    gb_sweep_design d = strcmp(kind, "lhs") == 0        ? GB_SWEEP_LHS
                        : strcmp(kind, "saltelli") == 0 ? GB_SWEEP_SALTELLI
                                                        : GB_SWEEP_GRID;
    if (d == GB_SWEEP_GRID)
        return gb_error_set(GB_EDATA, "sweep document: design kind '%s' is not lhs or saltelli",
                            kind);
    gb_sweep *g = gb_sweep_create_sampled(base, d, n, (uint64_t)seed);
    if (g == NULL)
        return gb_error_set(GB_EDATA, "sweep document: design: %s", last_message());
    for (size_t j = 0; j < json_array_size(factors); j++) {
        const json_t *f = json_array_get(factors, j);
        const char *key = json_string_value(json_object_get(f, "key"));
        const char *dist = json_string_value(json_object_get(f, "dist"));
        gb_dist dd;
        if (key == NULL || dist == NULL) {
            gb_sweep_destroy(g);
            return gb_error_set(GB_EDATA, "sweep document: design factor %zu needs 'key' and "
                                "'dist'", j + 1);
        }
        if (gb_dist_parse(dist, &dd) != GB_OK || gb_sweep_add_factor_dist(g, key, &dd) != GB_OK) {
            gb_error_set(GB_EDATA, "sweep document: design factor %zu: %s", j + 1,
                         last_message());
            gb_sweep_destroy(g);
            return GB_EDATA;
        }
    }
    if (g->n_factors == 0) {
        gb_sweep_destroy(g);
        return gb_error_set(GB_EDATA, "sweep document: the design has no factors");
    }
    *out = g;
    return GB_OK;
}

/* A design point's recorded values against the design drawn again from its seed:
 * equal, bit for bit (the sampler is portable; a difference is an edited file). */
static int design_values_match(const json_t *o, const gb_sweep *g, size_t k)
{
    if (g->design == GB_SWEEP_GRID)
        return GB_OK;
    const json_t *values = json_object_get(o, "values");
    for (size_t j = 0; j < g->n_factors; j++) {
        const json_t *v = json_object_get(values, g->factor[j].key);
        double want = g->values[k * g->n_factors + j];
        if (!json_is_number(v) || json_number_value(v) != want)
            return gb_error_set(GB_EDATA, "sweep document: point %zu: the value of %s is not "
                                "%.17g, which the design (seed %llu) gives", k, g->factor[j].key,
                                want, (unsigned long long)g->seed);
    }
    return GB_OK;
}

gb_sweep_result *gb_sweep_result_from_json(const json_t *doc)
{
    gb_sweep *g = NULL;
    gb_sweep_result *r = NULL;
    const char *fmt = json_string_value(json_object_get(doc, "format"));
    const json_t *ver = json_object_get(doc, "schema_version");
    if (!json_is_object(doc) || fmt == NULL || strcmp(fmt, "gearbench-sweep") != 0) {
        gb_error_set(GB_EDATA, "not a gearbench sweep document (no \"format\": "
                               "\"gearbench-sweep\")");
        return NULL;
    }
    if (!json_is_integer(ver) || json_integer_value(ver) != 1) {
        gb_error_set(GB_EDATA, "sweep document: schema_version is not 1");
        return NULL;
    }
    gb_params base;
    if (base_from_json(doc, &base) != GB_OK)
        return NULL;
    const json_t *design = json_object_get(doc, "design");
    if (design != NULL) {
        if (design_from_json(design, &base, &g) != GB_OK)
            return NULL;
    } else if ((g = gb_sweep_create(&base)) == NULL) {
        return NULL;
    }
    const json_t *grid = json_object_get(doc, "grid");
    const json_t *axes = grid ? json_object_get(grid, "axes") : NULL;
    if (!json_is_array(axes)) {
        gb_error_set(GB_EDATA, "sweep document: 'grid.axes' is missing");
        goto fail;
    }
    if (axes_from_json(axes, g) != GB_OK)
        goto fail;
    size_t total = 0, shard = 0, shards = 0, S = 0, order = 0;
    const json_t *js = json_object_get(doc, "shard"), *an = json_object_get(doc, "analysis");
    if (get_size(grid, "points", &total, "sweep document: grid") ||
        !json_is_object(js) || get_size(js, "index", &shard, "sweep document: shard") ||
        get_size(js, "count", &shards, "sweep document: shard") || !json_is_object(an) ||
        get_size(an, "samples_per_rev", &S, "sweep document: analysis") ||
        get_size(an, "mesh_order", &order, "sweep document: analysis")) {
        if (gb_error_code() == GB_OK || !json_is_object(js) || !json_is_object(an))
            gb_error_set(GB_EDATA, "sweep document: 'shard' or 'analysis' is missing");
        goto fail;
    }
    if (total != gb_sweep_point_count(g)) {
        gb_error_set(GB_EDATA, "sweep document: grid.points %zu does not match the axes (%zu)",
                     total, gb_sweep_point_count(g));
        goto fail;
    }
    if (shards < 1 || shard < 1 || shard > shards) {
        gb_error_set(GB_EDATA, "sweep document: shard %zu/%zu is not valid", shard, shards);
        goto fail;
    }
    const json_t *pts = json_object_get(doc, "points");
    if (!json_is_array(pts)) {
        gb_error_set(GB_EDATA, "sweep document: 'points' is missing");
        goto fail;
    }
    gb_contrib_options analysis = {.samples_per_rev = S, .mesh_order = order};
    r = result_new(g, &analysis, shard, shards, json_array_size(pts));
    if (r == NULL)
        goto fail;
    for (size_t i = 0; i < r->n; i++) {
        if (point_from_json(json_array_get(pts, i), r->grid, &r->points[i], i) != GB_OK ||
            design_values_match(json_array_get(pts, i), r->grid, r->points[i].index) != GB_OK)
            goto fail;
        if (!gb_sweep_shard_contains(r->points[i].index, shard, shards)) {
            gb_error_set(GB_EDATA, "sweep document: point %zu does not belong to shard %zu/%zu",
                         r->points[i].index, shard, shards);
            goto fail;
        }
        if (i > 0 && r->points[i].index <= r->points[i - 1].index) {
            gb_error_set(GB_EDATA, "sweep document: points are not in ascending order of index "
                                   "(at %zu)", r->points[i].index);
            goto fail;
        }
    }
    gb_sweep_destroy(g);
    return r;
fail:
    gb_sweep_result_destroy(r);
    gb_sweep_destroy(g);
    return NULL;
}

gb_sweep_result *gb_sweep_result_read_file(const char *path)
{
    if (path == NULL) {
        gb_error_set(GB_EINVAL, "sweep: no file");
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    json_error_t err;
    json_t *doc = json_loadf(f, JSON_REJECT_DUPLICATES, &err);
    fclose(f);
    gb_sweep_result *r = NULL;
    if (doc == NULL) {
        gb_error_set(GB_EDATA, "'%s' line %d: %s", path, err.line, err.text);
    } else {
        r = gb_sweep_result_from_json(doc);
        if (r == NULL)
            gb_error_prefix("'%s': ", path);
        json_decref(doc);
    }
    return r;
}

gb_sweep_result *gb_sweep_result_read(const char *dir)
{
    if (dir == NULL) {
        gb_error_set(GB_EINVAL, "sweep: no folder");
        return NULL;
    }
    size_t len = strlen(dir) + sizeof "/sweep.json";
    char *path = malloc(len);
    if (path == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    snprintf(path, len, "%s/sweep.json", dir);
    gb_sweep_result *r = gb_sweep_result_read_file(path);
    free(path);
    return r;
}

/* ---- merging ------------------------------------------------------------------------- */

/* The first difference between two grids (and analyses), or GB_OK. */
static int same_grid_as(const gb_sweep_result *a, const gb_sweep_result *b, const char *who);

static int same_grid(const gb_sweep_result *a, const gb_sweep_result *b, size_t ib)
{
    char who[32];
    snprintf(who, sizeof who, "part %zu", ib + 1);
    return same_grid_as(a, b, who);
}

/* b against a; `who` names b in the messages ("part 2", "the checkpoint") */
static int same_grid_as(const gb_sweep_result *a, const gb_sweep_result *b, const char *who)
{
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        const char *key = gb_params_key_name(i);
        char va[GB_PATH_MAX], vb[GB_PATH_MAX];
        if (gb_params_format(&a->grid->base, key, va, sizeof va) != GB_OK ||
            gb_params_format(&b->grid->base, key, vb, sizeof vb) != GB_OK)
            return gb_error_code();
        if (strcmp(va, vb) != 0)
            return gb_error_set(GB_EDATA, "%s comes from another grid: base parameter "
                                "%s is '%s', not '%s'", who, key, vb, va);
    }
    if (a->grid->n_axes != b->grid->n_axes)
        return gb_error_set(GB_EDATA, "%s comes from another grid: %zu varied "
                            "parameters, not %zu", who, b->grid->n_axes, a->grid->n_axes);
    for (size_t x = 0; x < a->grid->n_axes; x++) {
        const sweep_axis *p = &a->grid->axis[x], *q = &b->grid->axis[x];
        if (strcmp(p->key, q->key) != 0)
            return gb_error_set(GB_EDATA, "%s comes from another grid: axis %zu varies "
                                "'%s', not '%s'", who, x + 1, q->key, p->key);
        if (p->n != q->n)
            return gb_error_set(GB_EDATA, "%s comes from another grid: '%s' has %zu "
                                "values, not %zu", who, p->key, q->n, p->n);
        for (size_t i = 0; i < p->n; i++)
            if (strcmp(p->values[i], q->values[i]) != 0)
                return gb_error_set(GB_EDATA, "%s comes from another grid: value %zu of "
                                    "'%s' is '%s', not '%s'", who, i + 1, p->key,
                                    q->values[i], p->values[i]);
    }
    if (a->grid->design != b->grid->design || a->grid->samples != b->grid->samples ||
        a->grid->seed != b->grid->seed)
        return gb_error_set(GB_EDATA, "%s comes from another design: %s of %zu samples, seed "
                            "%llu; not %s of %zu, seed %llu", who, design_name(b->grid->design),
                            b->grid->samples, (unsigned long long)b->grid->seed,
                            design_name(a->grid->design), a->grid->samples,
                            (unsigned long long)a->grid->seed);
    if (a->grid->n_factors != b->grid->n_factors)
        return gb_error_set(GB_EDATA, "%s comes from another design: %zu sampled parameters, "
                            "not %zu", who, b->grid->n_factors, a->grid->n_factors);
    for (size_t j = 0; j < a->grid->n_factors; j++) {
        const sweep_factor *p = &a->grid->factor[j], *q = &b->grid->factor[j];
        char dp[96], dq[96];
        gb_dist_format(&p->dist, dp, sizeof dp);
        gb_dist_format(&q->dist, dq, sizeof dq);
        if (strcmp(p->key, q->key) != 0 || strcmp(dp, dq) != 0)
            return gb_error_set(GB_EDATA, "%s comes from another design: factor %zu is %s=%s, "
                                "not %s=%s", who, j + 1, q->key, dq, p->key, dp);
    }
    if (a->analysis.samples_per_rev != b->analysis.samples_per_rev ||
        a->analysis.mesh_order != b->analysis.mesh_order)
        return gb_error_set(GB_EDATA, "%s was analysed differently (samples per "
                            "revolution %zu, mesh order %zu; not %zu, %zu)", who,
                            b->analysis.samples_per_rev, b->analysis.mesh_order,
                            a->analysis.samples_per_rev, a->analysis.mesh_order);
    return GB_OK;
}

gb_sweep_result *gb_sweep_merge(const gb_sweep_result *const *parts, size_t n)
{
    if (parts == NULL || n == 0) {
        gb_error_set(GB_EINVAL, "sweep merge: no parts");
        return NULL;
    }
    for (size_t i = 0; i < n; i++)
        if (parts[i] == NULL) {
            gb_error_set(GB_EINVAL, "sweep merge: part %zu is NULL", i + 1);
            return NULL;
        }
    for (size_t i = 1; i < n; i++)
        if (same_grid(parts[0], parts[i], i) != GB_OK)
            return NULL;
    size_t total = gb_sweep_point_count(parts[0]->grid);
    /* owner[k]: 1 + the part holding point k, 0 while none does */
    size_t *owner = calloc(total, sizeof *owner);
    const gb_sweep_point **at = calloc(total, sizeof *at);
    gb_sweep_result *r = NULL;
    if (owner == NULL || at == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < parts[i]->n; j++) {
            size_t k = parts[i]->points[j].index;
            if (owner[k] != 0) {
                gb_error_set(GB_EDATA, "point %zu is in part %zu and in part %zu: the parts "
                             "overlap", k, owner[k], i + 1);
                goto done;
            }
            owner[k] = i + 1;
            at[k] = &parts[i]->points[j];
        }
    size_t missing = 0, first = 0;
    for (size_t k = 0; k < total; k++)
        if (owner[k] == 0 && missing++ == 0)
            first = k;
    if (missing > 0) {
        gb_error_set(GB_EDATA, "the parts hold %zu of the grid's %zu points: %zu missing, the "
                     "first is point %zu (shard %zu of %zu)", total - missing, total, missing,
                     first, parts[0]->shards > 0 ? first % parts[0]->shards + 1 : 1,
                     parts[0]->shards);
        goto done;
    }
    r = result_new(parts[0]->grid, &parts[0]->analysis, 1, 1, total);
    if (r == NULL)
        goto done;
    for (size_t k = 0; k < total; k++)
        r->points[k] = *at[k];
done:
    free(owner);
    free(at);
    return r;
}
