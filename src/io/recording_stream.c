/* A recording file read channel by channel (see recording_stream.h) through its
 * driver (driver.h): channels the driver holds in memory are served from there, the
 * others piece by piece into per-channel windows. */
#include "recording_stream.h"
#include "recording_internal.h"
#include "driver.h"
#include "gearbench/error.h"

#include <stdlib.h>
#include <string.h>

/* One channel's forward window: buf[0, w1 - w0) holds x[w0, w1); w1 is a multiple of
 * WINDOW_STEP (or the end). A window asked for beyond w1 keeps what it still needs and
 * appends steps: small, so that the window stays in cache (the file's chunks are
 * undone once each by the HDF5 layer, which keeps the last one per channel). */
enum { WINDOW_STEP = 8192 };

typedef struct window {
    gb_recording_stream *s;
    size_t index;
    double *buf;
    size_t cap;          /* samples */
    size_t w0, w1;
} window;

struct gb_recording_stream {
    char *path;
    gb_format format;
    gb_io_reader *r;     /* a file's driver, or NULL */
    const gb_recording *rec; /* a caller's recording (not owned), or NULL */
    size_t n;
    double **loaded;     /* [n]: channels read whole, else NULL */
    window **win;        /* [n]: channels' windows, created on demand */
};

void gb_recording_stream_close(gb_recording_stream *s)
{
    if (s == NULL)
        return;
    for (size_t i = 0; i < s->n; i++) {
        if (s->loaded != NULL)
            free(s->loaded[i]);
        if (s->win != NULL && s->win[i] != NULL) {
            free(s->win[i]->buf);
            free(s->win[i]);
        }
    }
    free(s->loaded);
    free(s->win);
    gb_io_close(s->r);
    free(s->path);
    free(s);
}

gb_recording_stream *gb_recording_stream_open(const char *path, const gb_read_options *opt)
{
    const gb_io_driver *d = NULL;
    gb_io_reader *r = gb_io_open(path, opt, &d);
    if (r == NULL)
        return NULL;
    gb_recording_stream *s = calloc(1, sizeof *s);
    if (s == NULL || (s->path = strdup(path)) == NULL) {
        free(s);
        gb_io_close(r);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->r = r;
    s->format = d->format;
    s->n = r->n;
    if ((s->loaded = calloc(s->n ? s->n : 1, sizeof *s->loaded)) == NULL ||
        (s->win = calloc(s->n ? s->n : 1, sizeof *s->win)) == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        gb_recording_stream_close(s);
        return NULL;
    }
    return s;
}

gb_recording_stream *gb_recording_stream_wrap(const gb_recording *rec)
{
    gb_recording_stream *s = calloc(1, sizeof *s);
    if (s == NULL || (s->path = strdup("(in memory)")) == NULL) {
        free(s);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->rec = rec;
    s->format = gb_recording_format(rec);
    s->n = gb_recording_count(rec);
    return s;
}

gb_format gb_recording_stream_format(const gb_recording_stream *s)
{
    return s->format;
}

size_t gb_recording_stream_count(const gb_recording_stream *s)
{
    return s->n;
}

int gb_recording_stream_channel(const gb_recording_stream *s, size_t i, gb_channel *out)
{
    if (i >= s->n)
        return gb_error_set(GB_EINVAL, "no channel %zu (the recording has %zu)", i, s->n);
    if (s->rec != NULL)
        return gb_recording_channel(s->rec, i, out);
    *out = s->r->ch[i];
    if (out->data == NULL)
        out->data = s->loaded[i];
    return GB_OK;
}

int gb_recording_stream_concurrent(const gb_recording_stream *s)
{
    return s->rec != NULL || (s->r != NULL && s->format == GB_FORMAT_HDF5);
}

int gb_recording_stream_find(const gb_recording_stream *s, const char *name)
{
    for (size_t i = 0; name != NULL && i < s->n; i++) {
        gb_channel ch;
        gb_recording_stream_channel(s, i, &ch);
        if (strcmp(ch.name, name) == 0)
            return (int)i;
    }
    return -1;
}

int gb_recording_stream_get(const gb_recording_stream *s, const char *name, gb_channel *out)
{
    int i = gb_recording_stream_find(s, name);
    if (i >= 0)
        return gb_recording_stream_channel(s, (size_t)i, out);
    if (s->rec != NULL)
        return gb_recording_get(s->rec, name, out);
    /* the message of a selection that names an absent channel */
    const char **names = malloc((s->n ? s->n : 1) * sizeof *names);
    if (names == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t k = 0; k < s->n; k++) {
        gb_channel ch;
        gb_recording_stream_channel(s, k, &ch);
        names[k] = ch.name;
    }
    const char *want[1] = { name != NULL ? name : "" };
    const gb_read_options one = { .channels = want, .n_channels = 1 };
    int rc = gb_io_selection_missing(&one, s->path, names, s->n);
    free(names);
    return rc;
}

const double *gb_recording_stream_load(gb_recording_stream *s, size_t i)
{
    gb_channel ch;
    if (gb_recording_stream_channel(s, i, &ch) != GB_OK)
        return NULL;
    if (ch.data != NULL || ch.length == 0)
        return ch.data;
    if (gb_io_load(s->r, i, &s->loaded[i]) != GB_OK)
        return NULL;
    return s->loaded[i];
}

static const double *window_read(void *ctx, size_t a, size_t b)
{
    window *w = ctx;
    gb_recording_stream *s = w->s;
    const size_t n = s->r->ch[w->index].length;
    if (a < w->w0 || a > w->w1)   /* a jump: start again at a's step */
        w->w0 = w->w1 = a / WINDOW_STEP * WINDOW_STEP;
    if (b > w->w1) {
        /* keep x[a, w1) (nothing after a jump), then append steps up to b's */
        const size_t keep = a < w->w1 ? a : w->w1;
        size_t end = (b + WINDOW_STEP - 1) / WINDOW_STEP * WINDOW_STEP;
        end = end < n ? end : n;
        if (end - keep > w->cap) {
            /* room for a few such spans: grown once or twice, then reused */
            size_t cap = 2 * (end - keep) + WINDOW_STEP;
            double *p = malloc(cap * sizeof *p);
            if (p == NULL) {
                gb_error_set(GB_ENOMEM, "out of memory");
                return NULL;
            }
            if (w->w1 > keep)
                memcpy(p, w->buf + (keep - w->w0), (w->w1 - keep) * sizeof *p);
            free(w->buf);
            w->buf = p;
            w->cap = cap;
        } else if (w->w1 > keep) {
            memmove(w->buf, w->buf + (keep - w->w0), (w->w1 - keep) * sizeof *w->buf);
        }
        w->w0 = keep;
        if (gb_io_read_range(s->r, w->index, w->w1, w->buf + (w->w1 - w->w0), end - w->w1) != GB_OK) {
            w->w0 = w->w1 = 0;   /* nothing held: a later call reads again */
            return NULL;
        }
        w->w1 = end;
    }
    return w->buf + (a - w->w0);
}

int gb_recording_stream_source(gb_recording_stream *s, size_t i, gb_sample_source *src)
{
    gb_channel ch;
    if (gb_recording_stream_channel(s, i, &ch) != GB_OK)
        return gb_error_code();
    *src = (gb_sample_source){ .length = ch.length, .data = ch.data };
    if (ch.data != NULL || ch.length == 0)
        return GB_OK;
    if (s->win[i] == NULL) {
        window *w = calloc(1, sizeof *w);
        if (w == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        w->s = s;
        w->index = i;
        s->win[i] = w;
    }
    src->window = window_read;
    src->ctx = s->win[i];
    return GB_OK;
}

/* ---- the public handle (gearbench/recording.h): a stream by another name ---- */

struct gb_recording_file {
    gb_recording_stream *s;
};

gb_recording_file *gb_recording_file_open(const char *path, const gb_read_options *opt)
{
    gb_recording_file *f = calloc(1, sizeof *f);
    if (f == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    if ((f->s = gb_recording_stream_open(path, opt)) == NULL) {
        free(f);
        return NULL;
    }
    return f;
}

void gb_recording_file_close(gb_recording_file *f)
{
    if (f == NULL)
        return;
    gb_recording_stream_close(f->s);
    free(f);
}

gb_format gb_recording_file_format(const gb_recording_file *f)
{
    return f->s->format;
}

size_t gb_recording_file_count(const gb_recording_file *f)
{
    return f->s->n;
}

int gb_recording_file_channel(const gb_recording_file *f, size_t i, gb_channel *out)
{
    return gb_recording_stream_channel(f->s, i, out);
}

int gb_recording_file_read(gb_recording_file *f, size_t i, size_t first, double *out, size_t len)
{
    gb_channel ch;
    int rc = gb_recording_stream_channel(f->s, i, &ch);
    if (rc != GB_OK)
        return rc;
    if (first > ch.length || len > ch.length - first)
        return gb_error_set(GB_EINVAL, "channel '%s': samples %zu to %zu are past its %zu", ch.name,
                            first, first + len, ch.length);
    if (len == 0)
        return GB_OK;
    if (ch.data != NULL) {
        memcpy(out, ch.data + first, len * sizeof *out);
        return GB_OK;
    }
    return gb_io_read_range(f->s->r, i, first, out, len);
}

int gb_recording_file_meta(gb_recording_file *f, gb_recording *rec)
{
    return f->s->r != NULL ? gb_io_meta(f->s->r, rec) : GB_OK;
}

gb_recording_stream *gb_recording_file_stream(gb_recording_file *f)
{
    return f->s;
}
