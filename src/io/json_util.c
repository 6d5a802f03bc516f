/* JSON helpers shared by every writer of results: text in UTF-8, arrays of doubles, atomic files. */
#include "gearbench/output.h"
#include "gearbench/error.h"
#include "common/utf8.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

json_t *gb_json_text(const char *s)
{
    if (s == NULL)
        return json_null();
    const size_t n = strlen(s);
    if (gb_utf8_invalid(s, n) == n)
        return json_stringn(s, n);
    char *t = gb_utf8_from_latin1_strays(s);
    json_t *v = t != NULL ? json_string(t) : NULL;
    free(t);
    return v;
}

int gb_json_set(json_t *obj, const char *key, json_t *v)
{
    if (key == NULL) {
        json_decref(v);
        return -1;
    }
    const size_t n = strlen(key);
    if (gb_utf8_invalid(key, n) == n)
        return json_object_set_new(obj, key, v);
    char *t = gb_utf8_from_latin1_strays(key);
    if (t == NULL) {
        json_decref(v);
        return -1;
    }
    int rc = json_object_set_new(obj, t, v);
    free(t);
    return rc;
}

json_t *gb_json_doubles(const double *x, size_t n)
{
    json_t *a = json_array();
    if (a == NULL)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        json_t *v = isfinite(x[i]) ? json_real(x[i]) : json_null();
        if (v == NULL || json_array_append_new(a, v) != 0) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

int gb_json_write_file(const json_t *doc, const char *path)
{
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL)
        return gb_error_code();
    if (json_dumpf(doc, gb_atomic_stream(f), JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17)) != 0) {
        gb_atomic_abort(f);
        return gb_error_set(GB_EIO, "cannot write '%s'", path);
    }
    fputc('\n', gb_atomic_stream(f));
    return gb_atomic_commit(f);
}
