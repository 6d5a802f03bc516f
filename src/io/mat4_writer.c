/* src/io/mat4_writer.c — MAT v4 written a block at a time, with a checksum
 * (gb_io_mat4_columns, column_writer.h; docs/io.md "MAT files", the v4 writer). After
 * MathWorks' "MAT-File Format" (level 4): each matrix a 20-byte header (type MOPT,
 * mrows, ncols, imagf, namlen), its NUL-terminated name, then its values column by
 * column; little-endian IEEE (M = 0). The variables and their bytes are what libmatio
 * wrote for the same recording: "channels" (the names, a uint8 text matrix, one per
 * row, blank-padded), "fs" when every channel has one rate, then per channel its vector
 * (N x 1, double or single), NAME_fs, NAME_unit (text), NAME_ppr, then each metadata
 * key as its own scalar or text (v4 has no struct; an empty string as " "). Around
 * them, the checksum (checksum.h): first the text GB_IO_MAT4_SUM_ANNOUNCE, last the
 * double GB_IO_MAT4_SUM_NAME, the CRC-32 of every byte before it.
 *
 * Each channel's values go to a scratch file beside the output as they come (spool.h);
 * finish writes the small variables and copies each channel in place, the CRC continued
 * over every byte. What it holds: a block. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "byte_buffer.h"
#include "checksum.h"
#include "column_writer.h"
#include "spool.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { T_DOUBLE = 0, T_SINGLE = 10, T_TEXT = 51 };   /* MOPT: P 0 / 1 / 5 (uint8), T 0 / 1 (text) */

typedef struct mat4_out {
    char *path;
    const gb_channel *ch;
    size_t n;
    int one_rate, float32;
    gb_io_spool *spool;
} mat4_out;

static void mat4_out_free(mat4_out *m)
{
    if (m == NULL)
        return;
    gb_io_spool_destroy(m->spool);
    free(m->path);
    free(m);
}

static void put_head(gb_io_bytes *b, uint32_t type, uint32_t rows, uint32_t cols, const char *name)
{
    gb_io_bytes_u32(b, type);
    gb_io_bytes_u32(b, rows);
    gb_io_bytes_u32(b, cols);
    gb_io_bytes_u32(b, 0);                           /* imagf: real */
    gb_io_bytes_u32(b, (uint32_t)strlen(name) + 1);  /* namlen, the NUL included */
    gb_io_bytes_put(b, name, strlen(name) + 1);
}

static void put_scalar(gb_io_bytes *b, const char *name, double x)
{
    put_head(b, T_DOUBLE, 1, 1, name);
    uint64_t u;
    memcpy(&u, &x, 8);
    gb_io_bytes_u64(b, u);
}

static void put_text(gb_io_bytes *b, const char *name, const char *s)
{
    put_head(b, T_TEXT, 1, (uint32_t)strlen(s), name);
    gb_io_bytes_put(b, s, strlen(s));
}

/* b's bytes to the output, the CRC continued; b emptied */
static int out_bytes(mat4_out *m, FILE *fp, uint32_t *crc, gb_io_bytes *b)
{
    int rc = GB_OK;
    if (b->failed)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    else if (fwrite(b->p, 1, b->n, fp) != b->n)
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", m->path, strerror(errno));
    if (rc == GB_OK)
        *crc = gb_io_crc32(*crc, b->p, b->n);
    b->n = 0;
    return rc;
}

static int mat4_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                      size_t n)
{
    /* the names were checked by the caller (gb_io_mat_check_names, version 4) */
    int one_rate;
    int rc = gb_io_mat_check_vectors(ch, n, path, &one_rate);
    if (rc != GB_OK)
        return rc;
    for (size_t i = 0; i < n; i++) {
        if (ch[i].length > (size_t)INT32_MAX)   /* mrows is a signed 32-bit count */
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' (%zu samples) is too long for "
                                "MAT v4 (at most 2^31 - 1 rows); write HDF5 or MAT v7.3 (--mat-version 7.3)",
                                path, ch[i].name, ch[i].length);
    }
    gb_atomic_file *probe = gb_atomic_open(path);
    if (probe == NULL)
        return gb_error_code();
    gb_atomic_abort(probe);
    mat4_out *m = calloc(1, sizeof *m);
    if (m == NULL || (m->path = strdup(path)) == NULL) {
        mat4_out_free(m);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    m->ch = ch;
    m->n = n;
    m->one_rate = one_rate;
    m->float32 = opt != NULL && opt->float32;
    if ((m->spool = gb_io_spool_create(path, n)) == NULL) {
        mat4_out_free(m);
        return gb_error_code();
    }
    *ctx = m;
    return GB_OK;
}

static int mat4_append(void *ctx, size_t i, const double *x, size_t n)
{
    mat4_out *m = ctx;
    enum { PER = 4096 };
    unsigned char le[PER * 8];
    int rc = GB_OK;
    for (size_t o = 0; rc == GB_OK && o < n; o += PER) {
        const size_t k = n - o < PER ? n - o : PER;
        rc = gb_io_spool_write(m->spool, i, le, gb_io_le_samples(le, x + o, k, m->float32));
    }
    return rc;
}

static void mat4_abort(void *ctx)
{
    mat4_out_free(ctx);
}

static int mat4_finish(void *ctx, const gb_recording *meta)
{
    mat4_out *m = ctx;
    const char *path = m->path;
    int rc = GB_OK;
    gb_atomic_file *af = gb_atomic_open(path);
    if (af == NULL)
        rc = gb_error_code();
    FILE *fp = af != NULL ? gb_atomic_stream(af) : NULL;
    uint32_t crc = 0;
    gb_io_bytes b = { 0 };
    if (rc == GB_OK) {
        unsigned char ann[128];
        gb_io_bytes_put(&b, ann, gb_io_mat4_sum_announce(ann));
        /* "channels": the names, one per row, blank-padded, column-major */
        size_t width = 0;
        for (size_t i = 0; i < m->n; i++)
            width = strlen(m->ch[i].name) > width ? strlen(m->ch[i].name) : width;
        put_head(&b, T_TEXT, (uint32_t)m->n, (uint32_t)width, "channels");
        for (size_t j = 0; j < width; j++)
            for (size_t i = 0; i < m->n; i++)
                gb_io_bytes_put(&b, j < strlen(m->ch[i].name) ? m->ch[i].name + j : " ", 1);
        if (m->one_rate)
            put_scalar(&b, "fs", m->ch[0].sample_rate);
    }
    for (size_t i = 0; rc == GB_OK && i < m->n; i++) {
        const gb_channel *c = &m->ch[i];
        put_head(&b, m->float32 ? T_SINGLE : T_DOUBLE, (uint32_t)c->length, 1, c->name);
        rc = out_bytes(m, fp, &crc, &b);
        if (rc == GB_OK && fflush(fp) != 0)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
        if (rc == GB_OK)
            rc = gb_io_spool_copy(m->spool, i, fileno(fp), &crc);
        char key[80];
        if (!m->one_rate) {
            snprintf(key, sizeof key, "%s_fs", c->name);
            put_scalar(&b, key, c->sample_rate);
        }
        if (c->unit != NULL && c->unit[0] != '\0') {
            snprintf(key, sizeof key, "%s_unit", c->name);
            put_text(&b, key, c->unit);
        }
        if (c->ppr > 0) {
            snprintf(key, sizeof key, "%s_ppr", c->name);
            put_scalar(&b, key, c->ppr);
        }
    }
    const size_t nm = meta != NULL ? gb_recording_meta_count(meta) : 0;
    for (size_t k = 0; rc == GB_OK && k < nm; k++) {
        int num;
        const char *key = gb_recording_meta_key(meta, k, &num);
        if (num) {
            double v = 0.0;
            gb_recording_get_meta_number(meta, key, &v);
            put_scalar(&b, key, v);
        } else {
            const char *v = "";
            gb_recording_get_meta_string(meta, key, &v);
            put_text(&b, key, v[0] != '\0' ? v : " ");   /* a 1 x 0 text matrix reads as nothing */
        }
    }
    if (rc == GB_OK)
        rc = out_bytes(m, fp, &crc, &b);
    if (rc == GB_OK) {
        unsigned char tr[GB_IO_MAT4_SUM_BYTES];
        gb_io_mat4_sum_trailer(tr, crc);
        if (fwrite(tr, 1, sizeof tr, fp) != sizeof tr || fflush(fp) != 0)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    }
    free(b.p);
    mat4_out_free(m);
    if (rc != GB_OK) {
        gb_atomic_abort(af);
        return rc;
    }
    return gb_atomic_commit(af);
}

const gb_io_column_format gb_io_mat4_columns = {
    .begin = mat4_begin,
    .append = mat4_append,
    .finish = mat4_finish,
    .abort = mat4_abort,
};
