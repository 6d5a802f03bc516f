/* sweep.json and sweep.csv (gearbench/results.h, the format in gearbench/insights.h's
 * gb_sweep_result_read), and the three files of a sweep folder. The sweep itself (grid,
 * run, read-back, merge) is src/validate/sweep.c. */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const ORDER_TEXT =
    "row-major: the last axis varies fastest; point k has index (k / stride_a) mod n_a on "
    "axis a, stride_a the product of the lengths of the later axes";

/* ---- JSON ---------------------------------------------------------------------------- */

static json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

/* A value that is a number in its entirety is written as one. */
static json_t *jvalue(const char *s)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (s[0] != '\0' && *end == '\0' && errno == 0 && isfinite(v))
        return json_real(v);
    return gb_json_text(s);
}


/* set and steal; returns non-zero on failure (value NULL or jansson refusing). */
static int jset(json_t *o, const char *key, json_t *v)
{
    return v == NULL || gb_json_set(o, key, v) != 0;
}

static json_t *contributions_json_full(const gb_contributions *c)
{
    json_t *doc = json_object();
    if (doc == NULL)
        return NULL;
    static const int body_order[GB_CONTRIB_BODIES] = {GB_BODY_GEAR, GB_BODY_WORM};
    for (int bi = 0; bi < GB_CONTRIB_BODIES; bi++) {
        int b = body_order[bi];
        json_t *body = json_object();
        if (jset(doc, gb_contrib_body_name(b), body))
            goto fail;
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            json_t *dir = json_object();
            if (jset(body, gb_contrib_dir_name(d), dir))
                goto fail;
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                const gb_contrib_value *v = &c->value[b][d][k];
                json_t *o = json_object();
                if (jset(dir, gb_contrib_kind_name(k), o) || jset(o, "mean", jnum(v->mean)) ||
                    jset(o, "harmonics", jnum(v->harmonics)))
                    goto fail;
                json_t *h = json_array();
                if (jset(o, "harmonic", h))
                    goto fail;
                for (int j = 0; j < GB_CONTRIB_HARMONICS; j++)
                    if (json_array_append_new(h, jnum(v->harmonic[j])) != 0)
                        goto fail;
            }
        }
    }
    return doc;
fail:
    json_decref(doc);
    return NULL;
}

static json_t *point_json(const gb_sweep *g, const gb_sweep_point *pt)
{
    json_t *o = json_object();
    if (o == NULL)
        return NULL;
    size_t idx[GB_SWEEP_MAX_AXES];
    if (jset(o, "index", json_integer((json_int_t)pt->index)) ||
        gb_sweep_point_indices(g, pt->index, idx) != GB_OK)
        goto fail;
    json_t *values = json_object();
    if (jset(o, "values", values))
        goto fail;
    for (size_t a = 0; a < gb_sweep_axis_count(g); a++)
        if (jset(values, gb_sweep_axis_key(g, a), jvalue(gb_sweep_axis_value(g, a, idx[a]))))
            goto fail;
    /* a sampled design's values: numbers, exactly (%.17g) */
    for (size_t j = 0; j < gb_sweep_factor_count(g); j++)
        if (jset(values, gb_sweep_factor_key(g, j), json_real(gb_sweep_point_value(g, pt->index, j))))
            goto fail;
    if (pt->status != GB_OK) {
        if (jset(o, "status", gb_json_text("error")) ||
            jset(o, "code", json_integer(pt->status)) ||
            jset(o, "error", gb_json_text(pt->message)))
            goto fail;
        return o;
    }
    const gb_contributions *c = &pt->result;
    char key[48];
    if (jset(o, "status", gb_json_text("ok")) || jset(o, "mean_rpm", jnum(c->mean_rpm)) ||
        jset(o, "efficiency", jnum(c->efficiency)) ||
        jset(o, "power_in_W", jnum(c->power_in_W)) ||
        jset(o, "power_out_W", jnum(c->power_out_W)) ||
        jset(o, "revolutions", json_integer((json_int_t)c->revolutions)) ||
        jset(o, "samples_per_rev", json_integer((json_int_t)c->samples_per_rev)) ||
        jset(o, "mesh_order", json_integer((json_int_t)c->mesh_order)))
        goto fail;
    json_t *index = json_object(), *mean = json_object();
    if (jset(o, "index_tsa", index) || jset(o, "bearing_mean", mean))
        goto fail;
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            gb_contrib_bearing_name(b, d, key, sizeof key);
            if (jset(index, key, jnum(c->bearing_index[b][d])) ||
                jset(mean, key, jnum(c->bearing_mean[b][d])))
                goto fail;
        }
    if (jset(index, "te", jnum(c->te_index)) ||
        jset(o, "contributions", contributions_json_full(c)))
        goto fail;
    return o;
fail:
    json_decref(o);
    return NULL;
}

/* ---- sampled designs (docs/uncertainty.md) ------------------------------------------ */

static const char *design_order_text(const gb_sweep *g)
{
    return gb_sweep_design_kind(g) == GB_SWEEP_LHS
               ? "Latin hypercube: point k is row k of the design (gb_lhs over the factors, in "
                 "the order given, from the seed)"
               : "Saltelli: points 0..n-1 are A, n..2n-1 are B, (2+i)n..(3+i)n-1 are AB_i (A "
                 "with factor i from B); A and B are the halves of a Latin hypercube in 2d "
                 "dimensions drawn from the seed";
}

static json_t *design_json(const gb_sweep *g)
{
    json_t *o = json_object(), *factors = json_array();
    gb_sweep_design kind = gb_sweep_design_kind(g);
    if (jset(o, "kind", gb_json_text(kind == GB_SWEEP_LHS ? "lhs" : "saltelli")) ||
        jset(o, "samples", json_integer((json_int_t)gb_sweep_samples(g))) ||
        jset(o, "seed", json_integer((json_int_t)gb_sweep_seed(g))) ||
        jset(o, "sampler", gb_json_text("xoshiro256** (splitmix64-seeded), Latin hypercube; "
                                       "normal quantile Acklam + Halley, truncated at 6 SD")) ||
        jset(o, "factors", factors))
        goto fail;
    for (size_t j = 0; j < gb_sweep_factor_count(g); j++) {
        const gb_dist *d = gb_sweep_factor_dist(g, j);
        char spec[96];
        json_t *f = json_object();
        if (f == NULL || json_array_append_new(factors, f) != 0 ||
            gb_dist_format(d, spec, sizeof spec) != GB_OK ||
            jset(f, "key", gb_json_text(gb_sweep_factor_key(g, j))) ||
            jset(f, "dist", gb_json_text(spec)) ||
            jset(f, "kind", gb_json_text(d->kind == GB_DIST_NORMAL ? "normal" : "uniform")) ||
            jset(f, d->kind == GB_DIST_NORMAL ? "mean" : "lo", json_real(d->a)) ||
            jset(f, d->kind == GB_DIST_NORMAL ? "sd" : "hi", json_real(d->b)))
            goto fail;
    }
    return o;
fail:
    json_decref(o);
    return NULL;
}

static json_t *band_json(const gb_sample_band *b)
{
    json_t *o = json_object();
    if (jset(o, "n", json_integer((json_int_t)b->n)) || jset(o, "mean", jnum(b->mean)) ||
        jset(o, "sd", jnum(b->sd)) || jset(o, "min", jnum(b->min)) || jset(o, "p5", jnum(b->p5)) ||
        jset(o, "p50", jnum(b->p50)) || jset(o, "p95", jnum(b->p95)) || jset(o, "max", jnum(b->max))) {
        json_decref(o);
        return NULL;
    }
    return o;
}

/* {"factor": value} over the factors */
static json_t *per_factor(const gb_sweep *g, const double *v)
{
    json_t *o = json_object();
    for (size_t j = 0; j < gb_sweep_factor_count(g); j++)
        if (jset(o, gb_sweep_factor_key(g, j), jnum(v[j]))) {
            json_decref(o);
            return NULL;
        }
    return o;
}

static json_t *uncertainty_json(const gb_sweep *g, const gb_sweep_uncertainty *u)
{
    json_t *o = json_object(), *qs = json_object();
    if (jset(o, "points", json_integer((json_int_t)u->points)) ||
        jset(o, "failed", json_integer((json_int_t)u->failed)) ||
        jset(o, "bands", gb_json_text(u->sobol ? "over the A and B rows (2n points)"
                                              : "over every point")) ||
        jset(o, "percentiles", gb_json_text("linear interpolation between order statistics at "
                                           "h = (n - 1) p")) ||
        (u->sobol && jset(o, "estimator",
                          gb_json_text("S_i = mean_j(f_B (f_ABi - f_A)) / V (Saltelli et al. 2010); "
                                      "S_Ti = mean_j((f_A - f_ABi)^2) / (2 V) (Jansen 1999); "
                                      "outputs centred on the mean of A and B, V their "
                                      "variance; 95 % intervals: percentile bootstrap"))) ||
        (u->sobol && jset(o, "bootstrap", json_integer(GB_SWEEP_BOOTSTRAP))) ||
        jset(o, "quantities", qs))
        goto fail;
    for (size_t q = 0; q < GB_SWEEP_QUANTITIES; q++) {
        const gb_sweep_uq_quantity *x = &u->q[q];
        json_t *jq = json_object();
        if (jset(qs, gb_sweep_quantity_name(q), jq) ||
            jset(jq, "unit", gb_json_text(gb_sweep_quantity_unit(q))) ||
            jset(jq, "band", band_json(&x->band)))
            goto fail;
        if (!u->sobol)
            continue;
        json_t *sob = json_object();
        if (jset(jq, "sobol", sob) || jset(sob, "used", json_integer((json_int_t)x->sobol.used)) ||
            jset(sob, "mean", jnum(x->sobol.mean)) || jset(sob, "variance", jnum(x->sobol.var)) ||
            jset(sob, "S", per_factor(g, x->S)) || jset(sob, "ST", per_factor(g, x->ST)) ||
            jset(sob, "S_lo", per_factor(g, x->S_lo)) || jset(sob, "S_hi", per_factor(g, x->S_hi)) ||
            jset(sob, "ST_lo", per_factor(g, x->ST_lo)) || jset(sob, "ST_hi", per_factor(g, x->ST_hi)))
            goto fail;
    }
    return o;
fail:
    json_decref(o);
    return NULL;
}

json_t *gb_sweep_result_json(const gb_sweep_result *r)
{
    if (r == NULL)
        return NULL;
    const gb_sweep *g = gb_sweep_result_grid(r);
    json_t *doc = json_object();
    if (doc == NULL)
        return NULL;
    if (jset(doc, "schema_version", json_integer(1)) ||
        jset(doc, "format", gb_json_text("gearbench-sweep")))
        goto fail;
    json_t *grid = json_object(), *axes = json_array();
    if (jset(doc, "grid", grid) || jset(grid, "axes", axes))
        goto fail;
    for (size_t a = 0; a < gb_sweep_axis_count(g); a++) {
        json_t *ax = json_object(), *vals = json_array();
        if (ax == NULL || json_array_append_new(axes, ax) != 0 ||
            jset(ax, "key", gb_json_text(gb_sweep_axis_key(g, a))) || jset(ax, "values", vals))
            goto fail;
        for (size_t i = 0; i < gb_sweep_axis_length(g, a); i++)
            if (json_array_append_new(vals, gb_json_text(gb_sweep_axis_value(g, a, i))) != 0)
                goto fail;
    }
    if (jset(grid, "points", json_integer((json_int_t)gb_sweep_point_count(g))) ||
        jset(grid, "order", gb_json_text(gb_sweep_design_kind(g) == GB_SWEEP_GRID ? ORDER_TEXT
                                        : design_order_text(g))))
        goto fail;
    if (gb_sweep_design_kind(g) != GB_SWEEP_GRID && jset(doc, "design", design_json(g)))
        goto fail;
    size_t index, count;
    gb_sweep_result_shard(r, &index, &count);
    json_t *shard = json_object();
    if (jset(doc, "shard", shard) || jset(shard, "index", json_integer((json_int_t)index)) ||
        jset(shard, "count", json_integer((json_int_t)count)) ||
        jset(shard, "rule", gb_json_text("point k belongs to shard (k mod count) + 1")))
        goto fail;
    json_t *base = json_object();
    if (jset(doc, "base", base))
        goto fail;
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        char buf[GB_PATH_MAX];
        const char *key = gb_params_key_name(i);
        if (gb_params_format(gb_sweep_base(g), key, buf, sizeof buf) != GB_OK ||
            jset(base, key, gb_json_text(buf)))
            goto fail;
    }
    json_t *an = json_object();
    if (jset(doc, "analysis", an) ||
        jset(an, "samples_per_rev", json_integer((json_int_t)gb_sweep_result_analysis(r)->samples_per_rev)) ||
        jset(an, "mesh_order", json_integer((json_int_t)gb_sweep_result_analysis(r)->mesh_order)) ||
        jset(an, "chain", gb_json_text("tach_worm, TSA over worm revolutions, orders; "
                                      "harmonics = orders Z_w, 2 Z_w, 3 Z_w")))
        goto fail;
    /* the bands and indices of a whole sampled design (not of a shard or a checkpoint:
     * those are computed after the merge) */
    if (gb_sweep_design_kind(g) != GB_SWEEP_GRID && index == 1 && count == 1 &&
        gb_sweep_result_count(r) == gb_sweep_point_count(g)) {
        gb_sweep_uncertainty *u = malloc(sizeof *u);
        json_t *ju = NULL;
        if (u != NULL && gb_sweep_uncertainty_compute(r, u) == GB_OK)
            ju = uncertainty_json(g, u);
        free(u);
        if (jset(doc, "uncertainty", ju))
            goto fail;
    }
    json_t *points = json_array();
    if (jset(doc, "points", points))
        goto fail;
    for (size_t i = 0; i < gb_sweep_result_count(r); i++) {
        json_t *p = point_json(g, gb_sweep_result_point(r, i));
        if (p == NULL || json_array_append_new(points, p) != 0)
            goto fail;
    }
    return doc;
fail:
    json_decref(doc);
    return NULL;
}

/* ---- writing ------------------------------------------------------------------------- */

int gb_sweep_write_json(const gb_sweep_result *r, const char *path)
{
    json_t *doc = gb_sweep_result_json(r);
    if (doc == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = gb_json_write_file(doc, path);
    json_decref(doc);
    return rc;
}

static void csv_text(FILE *f, const char *s)
{
    if (strpbrk(s, ",\"\n\r") == NULL) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static void csv_num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, ",%.17g", x);
    else
        fputc(',', f);
}

int gb_sweep_write_csv(const gb_sweep_result *r, const char *path)
{
    if (r == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "sweep: NULL argument");
    gb_atomic_file *af = gb_atomic_open(path);
    if (af == NULL)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    const gb_sweep *g = gb_sweep_result_grid(r);
    fputs("index", f);
    for (size_t a = 0; a < gb_sweep_param_count(g); a++) {
        fputc(',', f);
        csv_text(f, gb_sweep_param_key(g, a));
    }
    fputs(",status,mean_rpm,efficiency,power_in_W,power_out_W,revolutions", f);
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++)
            fprintf(f, ",bearing_%s_%s_mean_N", gb_contrib_body_name(b), gb_contrib_dir_name(d));
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++)
            fprintf(f, ",bearing_%s_%s_index_N", gb_contrib_body_name(b), gb_contrib_dir_name(d));
    fputs(",te_index_m", f);
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++)
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                const char *kn = gb_contrib_kind_name(k), *bn = gb_contrib_body_name(b),
                           *dn = gb_contrib_dir_name(d);
                fprintf(f, ",%s_%s_%s_mean_N,%s_%s_%s_harmonics_N", kn, bn, dn, kn, bn, dn);
            }
    fputs(",error\n", f);
    for (size_t i = 0; i < gb_sweep_result_count(r); i++) {
        const gb_sweep_point *pt = gb_sweep_result_point(r, i);
        fprintf(f, "%zu", pt->index);
        for (size_t a = 0; a < gb_sweep_param_count(g); a++) {
            char v[GB_PATH_MAX];
            fputc(',', f);
            if (gb_sweep_point_value_text(g, pt->index, a, v, sizeof v) == GB_OK)
                csv_text(f, v);
        }
        const gb_contributions *c = &pt->result;
        int ok = pt->status == GB_OK;
        fputs(ok ? ",ok" : ",error", f);
        double nan = NAN;
        csv_num(f, ok ? c->mean_rpm : nan);
        csv_num(f, ok ? c->efficiency : nan);
        csv_num(f, ok ? c->power_in_W : nan);
        csv_num(f, ok ? c->power_out_W : nan);
        if (ok)
            fprintf(f, ",%zu", c->revolutions);
        else
            fputc(',', f);
        for (int b = 0; b < GB_CONTRIB_BODIES; b++)
            for (int d = 0; d < GB_CONTRIB_DIRS; d++)
                csv_num(f, ok ? c->bearing_mean[b][d] : nan);
        for (int b = 0; b < GB_CONTRIB_BODIES; b++)
            for (int d = 0; d < GB_CONTRIB_DIRS; d++)
                csv_num(f, ok ? c->bearing_index[b][d] : nan);
        csv_num(f, ok ? c->te_index : nan);
        for (int b = 0; b < GB_CONTRIB_BODIES; b++)
            for (int d = 0; d < GB_CONTRIB_DIRS; d++)
                for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                    csv_num(f, ok ? c->value[b][d][k].mean : nan);
                    csv_num(f, ok ? c->value[b][d][k].harmonics : nan);
                }
        fputc(',', f);
        if (!ok)
            csv_text(f, pt->message);
        fputc('\n', f);
    }
    return gb_atomic_commit(af);
}

int gb_sweep_write(const gb_sweep_result *r, const char *dir)
{
    if (r == NULL || dir == NULL || dir[0] == '\0')
        return gb_error_set(GB_EINVAL, "sweep: no result or folder");
    int rc = gb_mkdir_p(dir);
    if (rc != GB_OK)
        return rc;
    size_t len = strlen(dir) + 16;
    char *path = malloc(len);
    if (path == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    snprintf(path, len, "%s/sweep.json", dir);
    rc = gb_sweep_write_json(r, path);
    if (rc == GB_OK) {
        snprintf(path, len, "%s/sweep.csv", dir);
        rc = gb_sweep_write_csv(r, path);
    }
    if (rc == GB_OK) {
        snprintf(path, len, "%s/sweep.html", dir);
        rc = gb_sweep_report_write(r, path);
    }
    free(path);
    return rc;
}
