/* src/io/recording_writer.c — gb_recording_writer (gearbench/recording.h): a recording
 * written as its samples come. HDF5 goes to its own appending writer (chunk by chunk,
 * recording_hdf5.c); MAT v5 and v7.3, TDMS and UFF58 take each channel's blocks as they come
 * (gb_io_column_format: a block per channel, or a scratch file beside the output);
 * CSV and WAV/W64/RF64/FLAC, whose rows interleave every channel, get each channel's samples
 * gathered here until every channel has some, and the rows that are complete handed to
 * the format (gb_io_row_format). What it holds: the samples a channel is ahead of the
 * slowest one (one block per channel when they are appended side by side, as simulate
 * and info -o do). MAT v7.3 goes a chunk at a time too (mat73_writer.c), and MAT v4
 * a block at a time (mat4_writer.c). */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "driver.h"
#include "recording_internal.h"
#include "column_writer.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct gb_recording_writer {
    gb_io_hdf5_writer *h5;            /* HDF5; else the row format below */
    const gb_io_row_format *fmt;
    const gb_io_column_format *cols;  /* else the column format */
    void *ctx;                        /* the format's, once begun */
    char *path;
    gb_write_options opt;
    size_t n, cap;
    gb_channel *ch;                   /* name, unit (owned), rate, ppr, length */
    double **buf;                     /* [n]: the samples not yet in a row */
    size_t *held, *bufcap;
    size_t rows;                      /* rows handed to the format */
};

gb_recording_writer *gb_recording_writer_create(const char *path, const gb_write_options *opt)
{
    if (path == NULL || path[0] == '\0') {
        gb_error_set(GB_EINVAL, "empty output path");
        return NULL;
    }
    gb_write_options o;
    if (gb_io_write_options(opt, &o) != GB_OK)
        return NULL;
    const gb_io_driver *d = o.format == GB_FORMAT_AUTO ? gb_io_writer_for(path) : gb_io_driver_of(o.format);
    const gb_format f = d != NULL ? d->format : o.format;
    const gb_io_row_format *fmt = f == GB_FORMAT_CSV ? &gb_io_csv_rows
                                  : f == GB_FORMAT_SNDFILE ? &gb_io_audio_rows : NULL;
    const int v5 = o.mat_version == 0 || o.mat_version == 5;
    const gb_io_column_format *cols = f == GB_FORMAT_TDMS ? &gb_io_tdms_columns
                                      : f == GB_FORMAT_UFF58 ? &gb_io_uff58_columns
                                      : f == GB_FORMAT_MAT && v5 ? &gb_io_mat5_columns
                                      : f == GB_FORMAT_MAT && o.mat_version == 73 ? &gb_io_mat73_columns
                                      : f == GB_FORMAT_MAT && o.mat_version == 4 ? &gb_io_mat4_columns : NULL;
    if (f != GB_FORMAT_HDF5 && fmt == NULL && cols == NULL) {
        gb_error_set(GB_EINVAL, "cannot write '%s' a block at a time: HDF5, CSV, WAV/W64/RF64, "
                     "MAT, TDMS and UFF58 are (not %s)", path, gb_format_name(f));
        return NULL;
    }
    gb_recording_writer *w = calloc(1, sizeof *w);
    if (w == NULL || (w->path = strdup(path)) == NULL) {
        free(w);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    w->opt = o;
    w->fmt = fmt;
    w->cols = cols;
    if (f == GB_FORMAT_HDF5 && (w->h5 = gb_io_hdf5_writer_create(path, &o)) == NULL) {
        free(w->path);
        free(w);
        return NULL;
    }
    return w;
}

static void free_rows(gb_recording_writer *w)
{
    for (size_t i = 0; i < w->n; i++) {
        free((char *)w->ch[i].name);
        free((char *)w->ch[i].unit);
        if (w->buf != NULL)
            free(w->buf[i]);
    }
    free(w->ch);
    free(w->buf);
    free(w->held);
    free(w->bufcap);
    free(w->path);
    free(w);
}

void gb_recording_writer_abort(gb_recording_writer *w)
{
    if (w == NULL)
        return;
    if (w->h5 != NULL)
        gb_io_hdf5_writer_abort(w->h5);
    if (w->ctx != NULL && w->fmt != NULL)
        w->fmt->abort(w->ctx);
    if (w->ctx != NULL && w->cols != NULL)
        w->cols->abort(w->ctx);
    free_rows(w);
}

int gb_recording_writer_add(gb_recording_writer *w, const char *name, const char *unit,
                            double sample_rate, int ppr, size_t length)
{
    if (w->h5 != NULL)
        return gb_io_hdf5_writer_add(w->h5, name, unit, sample_rate, ppr, length);
    if (w->ctx != NULL)
        return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' added after the samples "
                            "began", w->path, name != NULL ? name : "");
    if (name == NULL || name[0] == '\0')
        return gb_error_set(GB_EINVAL, "cannot write '%s': a channel without a name", w->path);
    if (w->n == w->cap) {
        size_t cap = w->cap ? 2 * w->cap : 16;
        gb_channel *c = realloc(w->ch, cap * sizeof *c);
        if (c != NULL)
            w->ch = c;
        double **b = c != NULL ? realloc(w->buf, cap * sizeof *b) : NULL;
        if (b != NULL)
            w->buf = b;
        size_t *h = b != NULL ? realloc(w->held, cap * sizeof *h) : NULL;
        if (h != NULL)
            w->held = h;
        size_t *bc = h != NULL ? realloc(w->bufcap, cap * sizeof *bc) : NULL;
        if (bc == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        w->bufcap = bc;
        w->cap = cap;
    }
    char *nm = strdup(name), *un = strdup(unit != NULL ? unit : "");
    if (nm == NULL || un == NULL) {
        free(nm);
        free(un);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    w->ch[w->n] = (gb_channel){ .name = nm, .unit = un, .sample_rate = sample_rate, .ppr = ppr,
                                .length = length };
    w->buf[w->n] = NULL;
    w->held[w->n] = w->bufcap[w->n] = 0;
    w->n++;
    return GB_OK;
}

/* 4, 5 or 73 when w writes MAT, else 0 */
static int mat_version(const gb_recording_writer *w)
{
    return w->cols == &gb_io_mat5_columns ? 5 : w->cols == &gb_io_mat73_columns ? 73
           : w->cols == &gb_io_mat4_columns ? 4 : 0;
}

static int begin(gb_recording_writer *w)
{
    if (w->ctx != NULL)
        return GB_OK;
    if (w->n == 0)
        return gb_error_set(GB_EINVAL, "cannot write '%s': no channel", w->path);
    void *ctx = NULL;
    int rc = GB_OK;
    int one_rate;
    const int mat = mat_version(w);
    if (mat != 0)   /* MAT's rules (recording_mat.c) */
        rc = gb_io_mat_check_names(w->ch, w->n, NULL, w->path, mat, &one_rate);
    if (rc == GB_OK)
        rc = w->cols != NULL ? w->cols->begin(&ctx, w->path, &w->opt, w->ch, w->n)
                             : w->fmt->begin(&ctx, w->path, &w->opt, w->ch, w->n);
    if (rc == GB_OK)
        w->ctx = ctx;
    return rc;
}

/* the rows every channel has reached, to the format */
static int emit(gb_recording_writer *w)
{
    size_t m = SIZE_MAX;
    for (size_t i = 0; i < w->n; i++)
        if (w->held[i] < m)
            m = w->held[i];
    if (m == 0)
        return GB_OK;
    int rc = w->fmt->rows(w->ctx, w->rows, m, (const double *const *)w->buf);
    if (rc != GB_OK)
        return rc;
    w->rows += m;
    for (size_t i = 0; i < w->n; i++) {
        w->held[i] -= m;
        memmove(w->buf[i], w->buf[i] + m, w->held[i] * sizeof **w->buf);
    }
    return GB_OK;
}

int gb_recording_writer_append(gb_recording_writer *w, size_t i, const double *x, size_t n)
{
    if (w->h5 != NULL)
        return gb_io_hdf5_writer_append(w->h5, i, x, n);
    if (i >= w->n)
        return gb_error_set(GB_EINVAL, "cannot write '%s': no channel %zu (%zu added)", w->path, i, w->n);
    gb_channel *c = &w->ch[i];
    if (n > c->length - w->rows - w->held[i])
        return gb_error_set(GB_EINVAL, "cannot write '%s': %zu more samples for a channel of %zu "
                            "(%zu given)", w->path, n, c->length, w->rows + w->held[i]);
    int rc = begin(w);
    if (rc != GB_OK || n == 0)
        return rc;
    if (w->cols != NULL) {
        /* each channel on its own: what it has had is in held[i] */
        if ((rc = w->cols->append(w->ctx, i, x, n)) != GB_OK)
            return rc;
        w->held[i] += n;
        return GB_OK;
    }
    if (w->held[i] + n > w->bufcap[i]) {
        size_t cap = w->bufcap[i] + w->bufcap[i] / 2;
        if (cap < w->held[i] + n)
            cap = w->held[i] + n;
        double *p = cap > SIZE_MAX / sizeof *p ? NULL : realloc(w->buf[i], cap * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory for the samples of '%s'", c->name);
        w->buf[i] = p;
        w->bufcap[i] = cap;
    }
    memcpy(w->buf[i] + w->held[i], x, n * sizeof *x);
    w->held[i] += n;
    return emit(w);
}

int gb_recording_writer_finish(gb_recording_writer *w, const gb_recording *meta)
{
    if (w->h5 != NULL) {
        int rc = gb_io_hdf5_writer_finish(w->h5, meta);
        w->h5 = NULL;
        free_rows(w);
        return rc;
    }
    int rc = begin(w);
    for (size_t i = 0; rc == GB_OK && i < w->n; i++)
        if (w->rows + w->held[i] != w->ch[i].length)
            rc = gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' got %zu of its %zu samples",
                              w->path, w->ch[i].name, w->rows + w->held[i], w->ch[i].length);
    int one_rate;
    if (rc == GB_OK && meta != NULL && mat_version(w) != 0)
        rc = gb_io_mat_check_names(w->ch, w->n, meta, w->path, mat_version(w), &one_rate);
    if (rc != GB_OK) {
        gb_recording_writer_abort(w);
        return rc;
    }
    rc = w->cols != NULL ? w->cols->finish(w->ctx, meta) : w->fmt->finish(w->ctx, meta);
    w->ctx = NULL;
    free_rows(w);
    return rc;
}
