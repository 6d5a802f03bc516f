/* The force contributions written out (gearbench/results.h): the README.md JSON
 * document and the CSV table. The numbers come from src/validate/contributions.c. */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

/* {"mean": m, "harmonics": h}; NaN/Inf as null like every writer of results. */
static json_t *value_json(const gb_contrib_value *v)
{
    json_t *o = json_object();
    if (o == NULL)
        return NULL;
    if (gb_json_set(o, "mean", isfinite(v->mean) ? json_real(v->mean) : json_null()) ||
        gb_json_set(o, "harmonics",
                            isfinite(v->harmonics) ? json_real(v->harmonics) : json_null())) {
        json_decref(o);
        return NULL;
    }
    return o;
}

json_t *gb_contributions_json(const gb_contributions *c)
{
    if (c == NULL)
        return NULL;
    json_t *doc = json_object();
    if (doc == NULL)
        return NULL;
    /* README.md writes the gear first. */
    static const int body_order[GB_CONTRIB_BODIES] = {GB_BODY_GEAR, GB_BODY_WORM};
    for (int bi = 0; bi < GB_CONTRIB_BODIES; bi++) {
        int b = body_order[bi];
        json_t *body = json_object();
        if (body == NULL || gb_json_set(doc, gb_contrib_body_name(b), body) != 0)
            goto fail;
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            json_t *dir = json_object();
            if (dir == NULL || gb_json_set(body, gb_contrib_dir_name(d), dir) != 0)
                goto fail;
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                json_t *v = value_json(&c->value[b][d][k]);
                if (v == NULL || gb_json_set(dir, gb_contrib_kind_name(k), v) != 0)
                    goto fail;
            }
        }
    }
    return doc;
fail:
    json_decref(doc);
    return NULL;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

int gb_contributions_write(const gb_contributions *c, const char *path)
{
    if (c == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "contributions: NULL argument");
    if (ends_with(path, ".json")) {
        json_t *doc = gb_contributions_json(c);
        if (doc == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        int rc = gb_json_write_file(doc, path);
        json_decref(doc);
        return rc;
    }
    if (!ends_with(path, ".csv"))
        return gb_error_set(GB_EINVAL, "'%s': the contributions are written as .json or .csv",
                            path);
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL)
        return gb_error_code();
    FILE *fp = gb_atomic_stream(f);
    fputs("body,direction,contribution,mean_N,harmonics_N,h1_N,h2_N,h3_N\n", fp);
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++)
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                const gb_contrib_value *v = &c->value[b][d][k];
                fprintf(fp, "%s,%s,%s,%.17g,%.17g,%.17g,%.17g,%.17g\n", gb_contrib_body_name(b),
                        gb_contrib_dir_name(d), gb_contrib_kind_name(k), v->mean, v->harmonics, v->harmonic[0],
                        v->harmonic[1], v->harmonic[2]);
            }
    return gb_atomic_commit(f);
}
