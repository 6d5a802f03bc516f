/* src/io/mat_writer.c — MAT v5 written a block at a time (gb_io_mat5_columns,
 * column_writer.h; docs/io.md "MAT files", the writer). libmatio writes a variable at
 * once, so the v5 file is written here after MathWorks' "MAT-File Format" (level 5):
 * a 128-byte header, then one data element per variable, each a miMATRIX (array flags,
 * dimensions, name, real part), wrapped in miCOMPRESSED (a zlib stream, adler32
 * included) unless --deflate 0. The variables and their order are libmatio's for the
 * same recording: "channels" (the names, a char matrix), "fs" when every channel has
 * one rate, then per channel its vector (n x 1, double or single), NAME_fs, NAME_unit,
 * NAME_ppr, and last the struct "meta".
 *
 * Each channel's element is deflated as its samples come, into a scratch file beside
 * the output (spool.h): its zlib stream lives from the channel's first sample to its
 * last, about 270 KB. Finish writes the header, the small variables and copies each
 * channel's element in place; the header text carries the CRC-32 of every byte after
 * it (checksum.h, GB_IO_MAT_SUM_PREFIX), which our reader verifies. What it holds: a
 * block, and a zlib stream per channel not yet complete. */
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
#include <unistd.h>
#include <zlib.h>

enum {
    MI_INT8 = 1, MI_INT32 = 5, MI_UINT32 = 6, MI_SINGLE = 7, MI_DOUBLE = 9, MI_MATRIX = 14,
    MI_COMPRESSED = 15, MI_UTF8 = 16,
    MX_STRUCT = 2, MX_CHAR = 4, MX_DOUBLE = 6, MX_SINGLE = 7,
};

/* ---- an element in memory (the small variables, and each channel's head) ---- */

static void pad8(gb_io_bytes *b)
{
    static const unsigned char zero[8] = { 0 };
    gb_io_bytes_put(b, zero, (8 - b->n % 8) % 8);
}

static size_t padded(size_t n)
{
    return (n + 7) / 8 * 8;
}

/* the bytes of a miMATRIX's contents before its real part: flags, dimensions, name */
static size_t head_bytes(const char *name)
{
    return 16 + 16 + 8 + padded(strlen(name));
}

/* a miMATRIX tag and its flags, dimensions and name; `contents` is every byte after
 * the tag (head_bytes + the real part's tag and padded data) */
static void put_matrix_head(gb_io_bytes *b, uint32_t contents, unsigned cls, uint32_t rows, uint32_t cols,
                            const char *name)
{
    gb_io_bytes_u32(b, MI_MATRIX);
    gb_io_bytes_u32(b, contents);
    gb_io_bytes_u32(b, MI_UINT32);
    gb_io_bytes_u32(b, 8);
    gb_io_bytes_u32(b, cls);
    gb_io_bytes_u32(b, 0);
    gb_io_bytes_u32(b, MI_INT32);
    gb_io_bytes_u32(b, 8);
    gb_io_bytes_u32(b, rows);
    gb_io_bytes_u32(b, cols);
    gb_io_bytes_u32(b, MI_INT8);
    gb_io_bytes_u32(b, (uint32_t)strlen(name));
    gb_io_bytes_put(b, name, strlen(name));
    pad8(b);
}

static void put_double_le(gb_io_bytes *b, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    gb_io_bytes_u32(b, (uint32_t)u);
    gb_io_bytes_u32(b, (uint32_t)(u >> 32));
}

static void put_scalar(gb_io_bytes *b, const char *name, double x)
{
    put_matrix_head(b, (uint32_t)(head_bytes(name) + 16), MX_DOUBLE, 1, 1, name);
    gb_io_bytes_u32(b, MI_DOUBLE);
    gb_io_bytes_u32(b, 8);
    put_double_le(b, x);
}

/* a 1 x bytes char row of UTF-8 (as libmatio writes MAT_T_UTF8 text) */
static void put_string(gb_io_bytes *b, const char *name, const char *s)
{
    const size_t n = strlen(s);
    put_matrix_head(b, (uint32_t)(head_bytes(name) + 8 + padded(n)), MX_CHAR, 1, (uint32_t)n, name);
    gb_io_bytes_u32(b, MI_UTF8);
    gb_io_bytes_u32(b, (uint32_t)n);
    gb_io_bytes_put(b, s, n);
    pad8(b);
}

/* ---- the writer ---- */

typedef struct mchan_out {
    z_stream z;
    int live;              /* z initialised and not ended */
    uint64_t written;      /* samples in */
    uint64_t element;      /* bytes of its element in the spool (tag included) */
} mchan_out;

typedef struct mat_out {
    char *path;
    const gb_channel *ch;
    size_t n;
    int one_rate, float32, level;   /* level: zlib's, 0 uncompressed */
    gb_io_spool *spool;
    mchan_out *c;
} mat_out;

static void mat_out_free(mat_out *m)
{
    if (m == NULL)
        return;
    for (size_t i = 0; m->c != NULL && i < m->n; i++)
        if (m->c[i].live)
            deflateEnd(&m->c[i].z);
    free(m->c);
    gb_io_spool_destroy(m->spool);
    free(m->path);
    free(m);
}

/* channel i's bytes p[n] into its element: deflated (flush: Z_FINISH at the end) or as
 * they are */
static int feed(mat_out *m, size_t i, const void *p, size_t n, int finish)
{
    mchan_out *c = &m->c[i];
    if (m->level == 0) {
        c->element += n;
        return gb_io_spool_write(m->spool, i, p, n);
    }
    unsigned char out[1 << 16];
    c->z.next_in = (unsigned char *)p;
    c->z.avail_in = (uInt)n;
    int zr;
    do {
        c->z.next_out = out;
        c->z.avail_out = sizeof out;
        zr = deflate(&c->z, finish ? Z_FINISH : Z_NO_FLUSH);
        if (zr == Z_STREAM_ERROR)
            return gb_error_set(GB_EIO, "cannot write '%s': zlib failed on channel '%s'", m->path,
                                m->ch[i].name);
        const size_t k = sizeof out - c->z.avail_out;
        c->element += k;
        int rc = gb_io_spool_write(m->spool, i, out, k);
        if (rc != GB_OK)
            return rc;
    } while (c->z.avail_out == 0 || (finish && zr != Z_STREAM_END));
    if (finish) {
        deflateEnd(&c->z);
        c->live = 0;
    }
    return GB_OK;
}

int gb_io_mat_check_vectors(const gb_channel *ch, size_t n, const char *path, int *one_rate)
{
    if (n == 0)
        return gb_error_set(GB_EINVAL, "cannot write '%s': the recording has no channels", path);
    *one_rate = 1;
    for (size_t i = 1; i < n; i++)
        *one_rate &= ch[i].sample_rate == ch[0].sample_rate;
    for (size_t i = 0; i < n; i++)
        if (ch[i].length < 2)
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has %zu sample%s; a MAT channel "
                                "is a vector of at least 2", path, ch[i].name, ch[i].length,
                                ch[i].length == 1 ? "" : "s");
    return GB_OK;
}

/* the bytes of channel i's miMATRIX after its tag */
static uint64_t data_contents(const mat_out *m, size_t i)
{
    const uint64_t bytes = (uint64_t)m->ch[i].length * (m->float32 ? 4 : 8);
    return head_bytes(m->ch[i].name) + 8 + padded(bytes);
}

static int mat5_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                      size_t n)
{
    /* the names were checked by the caller (gb_io_mat_check_names) */
    int one_rate;
    int rc = gb_io_mat_check_vectors(ch, n, path, &one_rate);
    if (rc != GB_OK)
        return rc;
    for (size_t i = 0; i < n; i++) {
        /* a miMATRIX's size is 32 bits; so is its miCOMPRESSED wrapper's */
        if ((uint64_t)ch[i].length * 8 + 256 > UINT32_MAX - (UINT32_MAX >> 10))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' (%zu samples) is too long for "
                                "a MAT v5 variable (4 GiB); write HDF5 or MAT v7.3 (--mat-version 7.3)",
                                path, ch[i].name, ch[i].length);
    }
    gb_atomic_file *probe = gb_atomic_open(path);
    if (probe == NULL)
        return gb_error_code();
    gb_atomic_abort(probe);
    mat_out *m = calloc(1, sizeof *m);
    if (m == NULL || (m->path = strdup(path)) == NULL || (m->c = calloc(n, sizeof *m->c)) == NULL) {
        mat_out_free(m);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    m->ch = ch;
    m->n = n;
    m->one_rate = one_rate;
    m->float32 = opt != NULL && opt->float32;
    m->level = opt == NULL || opt->deflate_level < 0 ? Z_DEFAULT_COMPRESSION : opt->deflate_level;
    if (m->level > 9)
        m->level = 9;
    if ((m->spool = gb_io_spool_create(path, n)) == NULL) {
        mat_out_free(m);
        return gb_error_code();
    }
    *ctx = m;
    return GB_OK;
}

/* channel i's first bytes: its zlib stream, the miMATRIX's head and its real part's tag */
static int start_channel(mat_out *m, size_t i)
{
    mchan_out *c = &m->c[i];
    if (m->level != 0) {
        if (deflateInit(&c->z, m->level) != Z_OK)
            return gb_error_set(GB_ENOMEM, "out of memory for the zlib stream of channel '%s'",
                                m->ch[i].name);
        c->live = 1;
    }
    gb_io_bytes b = { 0 };
    put_matrix_head(&b, (uint32_t)data_contents(m, i), m->float32 ? MX_SINGLE : MX_DOUBLE,
                    (uint32_t)m->ch[i].length, 1, m->ch[i].name);
    gb_io_bytes_u32(&b, m->float32 ? MI_SINGLE : MI_DOUBLE);
    gb_io_bytes_u32(&b, (uint32_t)((uint64_t)m->ch[i].length * (m->float32 ? 4 : 8)));
    int rc = b.failed ? gb_error_set(GB_ENOMEM, "out of memory") : feed(m, i, b.p, b.n, 0);
    free(b.p);
    return rc;
}

static int mat5_append(void *ctx, size_t i, const double *x, size_t n)
{
    mat_out *m = ctx;
    mchan_out *c = &m->c[i];
    int rc = GB_OK;
    if (c->written == 0 && n > 0)
        rc = start_channel(m, i);
    enum { PER = 4096 };
    unsigned char le[PER * 8];
    for (size_t o = 0; rc == GB_OK && o < n; o += PER) {
        const size_t k = n - o < PER ? n - o : PER;
        rc = feed(m, i, le, gb_io_le_samples(le, x + o, k, m->float32), 0);
    }
    c->written += n;
    if (rc == GB_OK && c->written == m->ch[i].length) {
        /* complete: the single's padding, and the stream's end */
        static const unsigned char zero[8] = { 0 };
        const size_t pad = m->float32 && m->ch[i].length % 2 ? 4 : 0;
        rc = feed(m, i, zero, pad, m->level != 0);
    }
    return rc;
}

static void mat5_abort(void *ctx)
{
    mat_out_free(ctx);
}

/* element b (a whole miMATRIX) to the output: wrapped in miCOMPRESSED unless level 0 */
static int out_element(mat_out *m, FILE *fp, uint32_t *crc, const gb_io_bytes *b)
{
    if (b->failed)
        return gb_error_set(GB_ENOMEM, "out of memory");
    const unsigned char *p = b->p;
    size_t n = b->n;
    unsigned char *z = NULL;
    unsigned char tag[8];
    if (m->level != 0) {
        uLongf zn = compressBound((uLong)b->n);
        if ((z = malloc(zn)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        if (compress2(z, &zn, b->p, (uLong)b->n, m->level) != Z_OK) {
            free(z);
            return gb_error_set(GB_EIO, "cannot write '%s': zlib failed", m->path);
        }
        gb_io_bytes t = { .p = tag, .cap = sizeof tag };
        gb_io_bytes_u32(&t, MI_COMPRESSED);
        gb_io_bytes_u32(&t, (uint32_t)zn);
        *crc = gb_io_crc32(*crc, tag, 8);
        if (fwrite(tag, 1, 8, fp) != 8) {
            free(z);
            return gb_error_set(GB_EIO, "cannot write '%s': %s", m->path, strerror(errno));
        }
        p = z;
        n = zn;
    }
    *crc = gb_io_crc32(*crc, p, n);
    int ok = fwrite(p, 1, n, fp) == n;
    free(z);
    return ok ? GB_OK : gb_error_set(GB_EIO, "cannot write '%s': %s", m->path, strerror(errno));
}

static int write_small(mat_out *m, FILE *fp, uint32_t *crc, const char *name, int is_string, double x,
                       const char *s)
{
    gb_io_bytes b = { 0 };
    if (is_string)
        put_string(&b, name, s);
    else
        put_scalar(&b, name, x);
    int rc = out_element(m, fp, crc, &b);
    free(b.p);
    return rc;
}

/* the struct "meta": 1 x 1, a field per key (a double or a char row), libmatio's layout */
static int write_meta(mat_out *m, FILE *fp, uint32_t *crc, const gb_recording *rec)
{
    const size_t nm = gb_recording_meta_count(rec);
    size_t longest = 0;
    for (size_t k = 0; k < nm; k++) {
        int num;
        size_t l = strlen(gb_recording_meta_key(rec, k, &num));
        longest = l > longest ? l : longest;
    }
    size_t width = longest + 1;   /* each field name NUL-terminated, the table a multiple of 8 */
    while (nm * width % 8 != 0)
        width++;
    gb_io_bytes fields = { 0 };
    for (size_t k = 0; k < nm; k++) {
        int num;
        const char *key = gb_recording_meta_key(rec, k, &num);
        if (num) {
            double v = 0.0;
            gb_recording_get_meta_number(rec, key, &v);
            put_scalar(&fields, "", v);
        } else {
            const char *v = "";
            gb_recording_get_meta_string(rec, key, &v);
            put_string(&fields, "", v);
        }
    }
    gb_io_bytes b = { 0 };
    const size_t contents = head_bytes("meta") + 8 + 8 + nm * width + fields.n;
    put_matrix_head(&b, (uint32_t)contents, MX_STRUCT, 1, 1, "meta");
    gb_io_bytes_u32(&b, 4u << 16 | MI_INT32);   /* the field name length, a small element */
    gb_io_bytes_u32(&b, (uint32_t)width);
    gb_io_bytes_u32(&b, MI_INT8);
    gb_io_bytes_u32(&b, (uint32_t)(nm * width));
    for (size_t k = 0; k < nm; k++) {
        int num;
        const char *key = gb_recording_meta_key(rec, k, &num);
        char name[80] = { 0 };
        memcpy(name, key, strlen(key) < sizeof name ? strlen(key) : sizeof name - 1);
        gb_io_bytes_put(&b, name, width < sizeof name ? width : sizeof name);
    }
    gb_io_bytes_put(&b, fields.p, fields.n);
    int rc = fields.failed ? gb_error_set(GB_ENOMEM, "out of memory") : out_element(m, fp, crc, &b);
    free(fields.p);
    free(b.p);
    return rc;
}

static int mat5_finish(void *ctx, const gb_recording *meta)
{
    mat_out *m = ctx;
    const char *path = m->path;
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < m->n; i++)
        if (m->c[i].element > UINT32_MAX)
            rc = gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' is too long for a MAT v5 "
                              "variable (4 GiB); write HDF5 or MAT v7.3", path, m->ch[i].name);
    gb_atomic_file *af = rc == GB_OK ? gb_atomic_open(path) : NULL;
    if (rc == GB_OK && af == NULL)
        rc = gb_error_code();
    FILE *fp = af != NULL ? gb_atomic_stream(af) : NULL;
    uint32_t crc = 0;
    if (rc == GB_OK) {
        /* the header: its text last (it holds the CRC), then the subsystem offset (none),
         * version 0x0100 and the endian indicator "IM" (little-endian) */
        unsigned char head[128];
        memset(head, ' ', 116);
        memset(head + 116, 0, 8);
        head[124] = 0x00;
        head[125] = 0x01;
        head[126] = 'I';
        head[127] = 'M';
        crc = gb_io_crc32(0, head + 116, 12);
        if (fwrite(head, 1, sizeof head, fp) != sizeof head)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    }
    if (rc == GB_OK) {
        /* "channels": the names, one per row, blank-padded, column-major */
        size_t width = 0;
        for (size_t i = 0; i < m->n; i++)
            width = strlen(m->ch[i].name) > width ? strlen(m->ch[i].name) : width;
        gb_io_bytes b = { 0 };
        const size_t bytes = m->n * width;
        put_matrix_head(&b, (uint32_t)(head_bytes("channels") + 8 + padded(bytes)), MX_CHAR, (uint32_t)m->n,
                        (uint32_t)width, "channels");
        gb_io_bytes_u32(&b, MI_UTF8);
        gb_io_bytes_u32(&b, (uint32_t)bytes);
        for (size_t j = 0; j < width; j++)
            for (size_t i = 0; i < m->n; i++)
                gb_io_bytes_put(&b, j < strlen(m->ch[i].name) ? m->ch[i].name + j : " ", 1);
        pad8(&b);
        rc = out_element(m, fp, &crc, &b);
        free(b.p);
    }
    if (rc == GB_OK && m->one_rate)
        rc = write_small(m, fp, &crc, "fs", 0, m->ch[0].sample_rate, NULL);
    for (size_t i = 0; rc == GB_OK && i < m->n; i++) {
        const gb_channel *c = &m->ch[i];
        if (m->level != 0) {
            unsigned char tag[8];
            gb_io_bytes t = { .p = tag, .cap = sizeof tag };
            gb_io_bytes_u32(&t, MI_COMPRESSED);
            gb_io_bytes_u32(&t, (uint32_t)m->c[i].element);
            crc = gb_io_crc32(crc, tag, 8);
            if (fwrite(tag, 1, 8, fp) != 8)
                rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
        }
        if (rc == GB_OK && fflush(fp) != 0)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
        if (rc == GB_OK)
            rc = gb_io_spool_copy(m->spool, i, fileno(fp), &crc);
        char key[80];
        if (rc == GB_OK && !m->one_rate) {
            snprintf(key, sizeof key, "%s_fs", c->name);
            rc = write_small(m, fp, &crc, key, 0, c->sample_rate, NULL);
        }
        if (rc == GB_OK && c->unit != NULL && c->unit[0] != '\0') {
            snprintf(key, sizeof key, "%s_unit", c->name);
            rc = write_small(m, fp, &crc, key, 1, 0.0, c->unit);
        }
        if (rc == GB_OK && c->ppr > 0) {
            snprintf(key, sizeof key, "%s_ppr", c->name);
            rc = write_small(m, fp, &crc, key, 0, c->ppr, NULL);
        }
    }
    if (rc == GB_OK && meta != NULL && gb_recording_meta_count(meta) > 0)
        rc = write_meta(m, fp, &crc, meta);
    if (rc == GB_OK && fflush(fp) != 0)
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    if (rc == GB_OK) {
        char text[116];
        gb_io_mat_sum_header(text, crc);
        if (pwrite(fileno(fp), text, sizeof text, 0) != (ssize_t)sizeof text)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    }
    mat_out_free(m);
    if (rc != GB_OK) {
        gb_atomic_abort(af);
        return rc;
    }
    return gb_atomic_commit(af);
}

const gb_io_column_format gb_io_mat5_columns = {
    .begin = mat5_begin,
    .append = mat5_append,
    .finish = mat5_finish,
    .abort = mat5_abort,
};
