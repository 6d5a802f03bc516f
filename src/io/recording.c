/* The in-memory recording (docs/io.md): named channels, each with its own rate,
 * unit and ppr, plus /meta numbers and strings. Readers hand their freshly read
 * buffers over with gb_recording_add_owned, so no channel is ever copied on input. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "recording_internal.h"
#include "common/name_index.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct channel {
    char *name;
    char *unit;
    double rate;
    int ppr;
    size_t length;
    double *data;
} channel;

typedef struct meta_entry {
    char *key;
    int is_number;
    double number;
    char *string;
} meta_entry;

struct gb_recording {
    channel *ch;
    size_t n_ch, cap_ch;
    gb_name_index names;     /* channel name -> index */
    meta_entry *meta;
    size_t n_meta, cap_meta;
    gb_format source;
};

gb_recording *gb_recording_create(void)
{
    gb_recording *rec = calloc(1, sizeof *rec);
    if (rec == NULL)
        gb_error_set(GB_ENOMEM, "out of memory");
    return rec;
}

static void channel_free(channel *c)
{
    free(c->name);
    free(c->unit);
    free(c->data);
}

void gb_recording_destroy(gb_recording *rec)
{
    if (rec == NULL)
        return;
    for (size_t i = 0; i < rec->n_ch; i++)
        channel_free(&rec->ch[i]);
    for (size_t i = 0; i < rec->n_meta; i++) {
        free(rec->meta[i].key);
        free(rec->meta[i].string);
    }
    free(rec->ch);
    free(rec->meta);
    gb_name_index_free(&rec->names);
    free(rec);
}

int gb_io_mul_size(size_t n, size_t size, size_t *out, const char *what)
{
    if (size != 0 && n > SIZE_MAX / size)
        return gb_error_set(GB_ENOMEM, "%s is too large (%zu x %zu bytes)", what, n, size);
    *out = n * size;
    return GB_OK;
}

/* Grow an array of `elem`-byte items to hold one more; doubling keeps adds O(1). */
static int grow(void **array, size_t *cap, size_t count, size_t elem)
{
    if (count < *cap)
        return GB_OK;
    size_t new_cap = *cap ? *cap * 2 : 8, bytes = 0;
    if (new_cap < *cap || gb_io_mul_size(new_cap, elem, &bytes, "channel table") != GB_OK)
        return gb_error_set(GB_ENOMEM, "out of memory");
    void *p = realloc(*array, bytes);
    if (p == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    *array = p;
    *cap = new_cap;
    return GB_OK;
}

int gb_recording_add_owned(gb_recording *rec, const char *name, const char *unit,
                           double sample_rate_hz, double *data, size_t n)
{
    int rc = GB_OK;
    if (rec == NULL) {
        rc = gb_error_set(GB_EINVAL, "no recording");
    } else if (name == NULL || name[0] == '\0') {
        rc = gb_error_set(GB_EINVAL, "empty channel name");
    } else if (gb_recording_find(rec, name) >= 0) {
        rc = gb_error_set(GB_EINVAL, "duplicate channel '%s'", name);
    } else if (!isfinite(sample_rate_hz) || sample_rate_hz <= 0.0) {
        rc = gb_error_set(GB_EINVAL, "channel '%s': sample rate %g Hz is not finite and > 0",
                          name, sample_rate_hz);
    } else if (data == NULL && n > 0) {
        rc = gb_error_set(GB_EINVAL, "channel '%s': no data for %zu samples", name, n);
    }
    if (rc == GB_OK)
        rc = grow((void **)&rec->ch, &rec->cap_ch, rec->n_ch, sizeof *rec->ch);
    if (rc != GB_OK) {
        free(data);
        return rc;
    }
    channel c = { .name = strdup(name), .unit = strdup(unit ? unit : ""),
                  .rate = sample_rate_hz, .ppr = 0, .length = n, .data = data };
    if (c.name == NULL || c.unit == NULL ||
        gb_name_index_put(&rec->names, c.name, rec->n_ch, NULL) != GB_OK) {
        channel_free(&c);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    rec->ch[rec->n_ch++] = c;
    return GB_OK;
}

int gb_recording_add(gb_recording *rec, const char *name, const char *unit,
                     double sample_rate_hz, const double *data, size_t n)
{
    if (data == NULL && n > 0)
        return gb_error_set(GB_EINVAL, "channel '%s': no data for %zu samples",
                            name ? name : "", n);
    size_t bytes = 0;
    int rc = gb_io_mul_size(n, sizeof(double), &bytes, "channel");
    if (rc != GB_OK)
        return rc;
    double *copy = NULL;
    if (n > 0) {
        copy = malloc(bytes);
        if (copy == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)",
                                name ? name : "", n);
        memcpy(copy, data, bytes);
    }
    return gb_recording_add_owned(rec, name, unit, sample_rate_hz, copy, n);
}

int gb_recording_remove(gb_recording *rec, size_t index)
{
    if (rec == NULL || index >= rec->n_ch)
        return gb_error_set(GB_EINVAL, "no channel %zu (the recording has %zu)",
                            index, rec ? rec->n_ch : 0);
    channel_free(&rec->ch[index]);
    memmove(&rec->ch[index], &rec->ch[index + 1], (rec->n_ch - index - 1) * sizeof *rec->ch);
    rec->n_ch--;
    /* the later indices moved down: index them again (a table of distinct names,
     * big enough already, so this cannot fail) */
    gb_name_index_clear(&rec->names);
    for (size_t i = 0; i < rec->n_ch; i++)
        gb_name_index_put(&rec->names, rec->ch[i].name, i, NULL);
    return GB_OK;
}

size_t gb_recording_count(const gb_recording *rec)
{
    return rec ? rec->n_ch : 0;
}

int gb_recording_find(const gb_recording *rec, const char *name)
{
    if (rec == NULL || name == NULL)
        return -1;
    long i = gb_name_index_get(&rec->names, name);
    return i >= 0 && i <= INT_MAX ? (int)i : -1;
}

int gb_recording_channel(const gb_recording *rec, size_t index, gb_channel *out)
{
    if (rec == NULL || out == NULL || index >= rec->n_ch)
        return gb_error_set(GB_EINVAL, "no channel %zu (the recording has %zu)",
                            index, rec ? rec->n_ch : 0);
    const channel *c = &rec->ch[index];
    *out = (gb_channel){ .name = c->name, .unit = c->unit, .sample_rate = c->rate,
                         .ppr = c->ppr, .length = c->length, .data = c->data };
    return GB_OK;
}

int gb_recording_get(const gb_recording *rec, const char *name, gb_channel *out)
{
    int i = gb_recording_find(rec, name);
    if (i >= 0)
        return gb_recording_channel(rec, (size_t)i, out);
    char list[768];
    size_t used = 0;
    list[0] = '\0';
    for (size_t k = 0; rec != NULL && k < rec->n_ch && used < sizeof list; k++) {
        int w = snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "", rec->ch[k].name);
        if (w < 0)
            break;
        used += (size_t)w;
    }
    return gb_error_set(GB_ENOTFOUND, "no channel '%s' (available: %s)", name ? name : "",
                        list[0] ? list : "none");
}

int gb_recording_set_ppr(gb_recording *rec, size_t index, int ppr)
{
    if (rec == NULL || index >= rec->n_ch)
        return gb_error_set(GB_EINVAL, "no channel %zu (the recording has %zu)",
                            index, rec ? rec->n_ch : 0);
    if (ppr < 0)
        return gb_error_set(GB_EINVAL, "channel '%s': ppr %d is negative", rec->ch[index].name, ppr);
    rec->ch[index].ppr = ppr;
    return GB_OK;
}

int gb_recording_set_unit(gb_recording *rec, size_t index, const char *unit)
{
    if (rec == NULL || index >= rec->n_ch)
        return gb_error_set(GB_EINVAL, "no channel %zu (the recording has %zu)",
                            index, rec ? rec->n_ch : 0);
    char *u = strdup(unit ? unit : "");
    if (u == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    free(rec->ch[index].unit);
    rec->ch[index].unit = u;
    return GB_OK;
}

static meta_entry *meta_find(const gb_recording *rec, const char *key)
{
    for (size_t i = 0; rec != NULL && key != NULL && i < rec->n_meta; i++)
        if (strcmp(rec->meta[i].key, key) == 0)
            return &rec->meta[i];
    return NULL;
}

/* The slot for `key`, appended when new; its old string freed. */
static int meta_slot(gb_recording *rec, const char *key, meta_entry **out)
{
    if (rec == NULL)
        return gb_error_set(GB_EINVAL, "no recording");
    if (key == NULL || key[0] == '\0')
        return gb_error_set(GB_EINVAL, "empty metadata key");
    meta_entry *e = meta_find(rec, key);
    if (e == NULL) {
        int rc = grow((void **)&rec->meta, &rec->cap_meta, rec->n_meta, sizeof *rec->meta);
        if (rc != GB_OK)
            return rc;
        char *k = strdup(key);
        if (k == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        e = &rec->meta[rec->n_meta++];
        *e = (meta_entry){ .key = k };
    }
    *out = e;
    return GB_OK;
}

int gb_recording_set_meta_number(gb_recording *rec, const char *key, double value)
{
    meta_entry *e = NULL;
    int rc = meta_slot(rec, key, &e);
    if (rc != GB_OK)
        return rc;
    free(e->string);
    e->string = NULL;
    e->is_number = 1;
    e->number = value;
    return GB_OK;
}

int gb_recording_meta_copy(gb_recording *dst, const gb_recording *src)
{
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < gb_recording_meta_count(src); i++) {
        int is_number;
        const char *key = gb_recording_meta_key(src, i, &is_number);
        if (is_number) {
            double v;
            gb_recording_get_meta_number(src, key, &v);
            rc = gb_recording_set_meta_number(dst, key, v);
        } else {
            const char *v;
            gb_recording_get_meta_string(src, key, &v);
            rc = gb_recording_set_meta_string(dst, key, v);
        }
    }
    return rc;
}

int gb_recording_set_meta_string(gb_recording *rec, const char *key, const char *value)
{
    char *s = strdup(value ? value : "");
    if (s == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    meta_entry *e = NULL;
    int rc = meta_slot(rec, key, &e);
    if (rc != GB_OK) {
        free(s);
        return rc;
    }
    free(e->string);
    e->string = s;
    e->is_number = 0;
    e->number = 0.0;
    return GB_OK;
}

int gb_recording_get_meta_number(const gb_recording *rec, const char *key, double *value)
{
    const meta_entry *e = meta_find(rec, key);
    if (e == NULL)
        return gb_error_set(GB_ENOTFOUND, "no metadata '%s'", key ? key : "");
    if (!e->is_number)
        return gb_error_set(GB_EINVAL, "metadata '%s' is a string, not a number", key);
    *value = e->number;
    return GB_OK;
}

int gb_recording_get_meta_string(const gb_recording *rec, const char *key, const char **value)
{
    const meta_entry *e = meta_find(rec, key);
    if (e == NULL)
        return gb_error_set(GB_ENOTFOUND, "no metadata '%s'", key ? key : "");
    if (e->is_number)
        return gb_error_set(GB_EINVAL, "metadata '%s' is a number, not a string", key);
    *value = e->string;
    return GB_OK;
}

size_t gb_recording_meta_count(const gb_recording *rec)
{
    return rec ? rec->n_meta : 0;
}

const char *gb_recording_meta_key(const gb_recording *rec, size_t index, int *is_number)
{
    if (rec == NULL || index >= rec->n_meta)
        return NULL;
    if (is_number != NULL)
        *is_number = rec->meta[index].is_number;
    return rec->meta[index].key;
}

gb_format gb_recording_format(const gb_recording *rec)
{
    return rec ? rec->source : GB_FORMAT_AUTO;
}

void gb_io_set_source_format(gb_recording *rec, gb_format format)
{
    if (rec != NULL)
        rec->source = format;
}

const char *gb_format_name(gb_format format)
{
    switch (format) {
    case GB_FORMAT_HDF5: return "hdf5";
    case GB_FORMAT_SNDFILE: return "sndfile";
    case GB_FORMAT_CSV: return "csv";
    case GB_FORMAT_MAT: return "mat";
    case GB_FORMAT_TDMS: return "tdms";
    case GB_FORMAT_UFF58: return "uff58";
    case GB_FORMAT_AUTO: break;
    }
    return "auto";
}

/* ---- channel selection (gb_read_options.channels) ---- */

static int selection_all(const gb_read_options *opt)
{
    return opt == NULL || opt->channels == NULL;
}

int gb_io_selection_check(const gb_read_options *opt)
{
    if (selection_all(opt))
        return GB_OK;
    if (opt->n_channels == 0)
        return gb_error_set(GB_EINVAL, "an empty channel selection");
    for (size_t i = 0; i < opt->n_channels; i++) {
        const char *a = opt->channels[i];
        if (a == NULL || a[0] == '\0')
            return gb_error_set(GB_EINVAL, "empty channel name in the selection");
        for (size_t j = 0; j < i; j++)
            if (strcmp(a, opt->channels[j]) == 0)
                return gb_error_set(GB_EINVAL, "channel '%s' selected twice", a);
    }
    return GB_OK;
}

int gb_io_selected(const gb_read_options *opt, const char *name)
{
    if (selection_all(opt))
        return 1;
    for (size_t i = 0; i < opt->n_channels; i++)
        if (strcmp(opt->channels[i], name) == 0)
            return 1;
    return 0;
}

int gb_io_selection_missing(const gb_read_options *opt, const char *path,
                            const char *const *names, size_t n)
{
    if (selection_all(opt))
        return GB_OK;
    for (size_t i = 0; i < opt->n_channels; i++) {
        size_t k = 0;
        while (k < n && strcmp(names[k], opt->channels[i]) != 0)
            k++;
        if (k < n)
            continue;
        char list[768];
        size_t used = 0;
        list[0] = '\0';
        for (size_t j = 0; j < n && used < sizeof list; j++) {
            int w = snprintf(list + used, sizeof list - used, "%s%s", j ? ", " : "", names[j]);
            if (w < 0)
                break;
            used += (size_t)w;
        }
        return gb_error_set(GB_ENOTFOUND, "no channel '%s' in '%s' (available: %s)",
                            opt->channels[i], path, list[0] ? list : "none");
    }
    return GB_OK;
}
