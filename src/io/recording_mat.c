/* MATLAB MAT v4, v5 and v7.3 recordings read through libmatio (the layouts understood and
 * written are described in docs/io.md, "MAT files"); written by gearbench itself, a block
 * at a time with a checksum: mat_writer.c (v5), mat73_writer.c (v7.3), mat4_writer.c (v4).
 *
 * Reading: every top-level real numeric vector (any numeric class, logical too) is a
 * channel; a real 2-D matrix whose shorter side is at most MAX_SPLIT is split into
 * NAME_1..NAME_k along that side; a 1x1 struct with a data field is a channel named
 * after the struct (rate, unit, ppr from its fields); a struct `meta` and the scalars
 * and strings no channel claims are the metadata. The rate comes from the channel's
 * own `NAME_fs`/`NAME_dt` (or struct field), else a top-level fs/Fs/sample_rate/...
 * or dt scalar, else a uniform time vector t/time, else opt->rate_hz (--rate).
 * A file that lists its channels in a char matrix `channels` (what our writer puts
 * there) is read exactly: those variables and no others.
 *
 * Streaming: v7.3 numeric variables are read range by range (Mat_VarReadData); a v7.3
 * vector in chunks of LE floats is decoded here chunk by chunk with libdeflate (and,
 * loaded whole, on every core). A v5 top-level vector or column of a real numeric
 * variable is read by range here (v5_range): uncompressed, by pread of its data
 * element, which our walk located; compressed (MATLAB's default: one zlib stream per
 * variable), by a zlib stream per channel that goes on from where the last read
 * stopped and starts again for a read behind it. Loaded whole (gb_recording_read), a
 * compressed v5 variable is inflated by libdeflate at once (checksum checked); v4, a
 * row of a k x N matrix and a struct field are read whole, once, and kept as doubles
 * until handed over.
 * Before libmatio reads a v4 or v5 file we walk its elements ourselves (compressed
 * headers inflated with zlib, structs and cells down to their nested variables): a
 * truncated file, or a part claiming more than its variable holds, is refused here,
 * because libmatio's readers do not report short reads and allocate what a header
 * claims. Every libmatio call on a v7.3 file (HDF5 inside) runs under
 * gb_io_hdf5_lock; libmatio's log goes to a per-thread buffer (the library never
 * prints), and a critical message during a read makes it fail. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "recording_internal.h"
#include "driver.h"
#include "common/name_index.h"
#include "common/big_alloc.h"
#include "mat_subsystem.h"
#include "checksum.h"
#include "column_writer.h"
#include "mat73.h"

#include <hdf5.h>
#include <libdeflate.h>
#include <matio.h>
#include <zlib.h>
#include <errno.h>
#include <fcntl.h>
#include <unistd.h>
#include <ctype.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The shorter side of a matrix split into channels (DAQ exports: one column per
 * channel); a wider matrix (an image, a spectrogram) is not a recording. */
enum { MAX_SPLIT = 64 };
/* Deflate cannot shrink data more than about 1032:1. */
enum { MAX_INFLATE_RATIO = 1100 };
/* Variables in one file (guards the open against a file of millions of tiny ones). */
enum { MAX_VARS = 100000 };

/* ---- libmatio's log: captured, never printed ---- */

static _Thread_local char mat_log[256];
static _Thread_local int mat_log_critical;
static pthread_once_t log_once = PTHREAD_ONCE_INIT;

static void log_func(int level, char *message)
{
    if (level & (MATIO_LOG_LEVEL_CRITICAL | MATIO_LOG_LEVEL_ERROR)) {
        if (!mat_log_critical) {
            /* the first line: libmatio appends HDF5's whole error stack */
            const char *m = message ? message : "";
            snprintf(mat_log, sizeof mat_log, "%.*s", (int)strcspn(m, "\n"), m);
        }
        mat_log_critical = 1;
    }
}

static void log_init(void)
{
    Mat_LogInitFunc("gearbench", log_func);
}

static void log_clear(void)
{
    pthread_once(&log_once, log_init);
    mat_log[0] = '\0';
    mat_log_critical = 0;
}

static const char *log_text(void)
{
    return mat_log[0] ? mat_log : "corrupt data";
}

/* ---- the header ---- */

/* v5/v7.3: 116 bytes of text starting "MATLAB", 8 bytes of subsystem offset, version
 * 0x0100 (v5) or 0x0200 (v7.3) and the endian indicator "IM" (little) or "MI". */
static int header_version(const unsigned char *h, size_t n, int *big_endian)
{
    if (n < 128 || memcmp(h, "MATLAB ", 7) != 0)
        return 0;
    int be;
    if (h[126] == 'I' && h[127] == 'M')
        be = 0;
    else if (h[126] == 'M' && h[127] == 'I')
        be = 1;
    else
        return 0;
    unsigned v = be ? (unsigned)h[124] << 8 | h[125] : (unsigned)h[125] << 8 | h[124];
    if (big_endian != NULL)
        *big_endian = be;
    return v == 0x0100 ? 5 : v == 0x0200 ? 73 : 0;
}

static uint32_t get_u32(const unsigned char *b, int be)
{
    return be ? (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3]
              : (uint32_t)b[3] << 24 | (uint32_t)b[2] << 16 | (uint32_t)b[1] << 8 | b[0];
}

/* A v4 matrix header at b[n] (20 bytes + name): type MOPT (M 0 little / 1 big
 * endian IEEE, O 0, P 0..5 double/single/int32/int16/uint16/uint8, T 0..2 full/
 * text/sparse), mrows, ncols, imagf 0/1, namlen; the NUL-terminated printable name
 * starting with a letter. *bytes = the whole matrix (header, name, data). */
static int v4_header(const unsigned char *b, size_t n, uint64_t *bytes)
{
    if (n < 20)
        return 0;
    for (int be = 0; be <= 1; be++) {
        uint32_t type = get_u32(b, be), mrows = get_u32(b + 4, be), ncols = get_u32(b + 8, be);
        uint32_t imagf = get_u32(b + 12, be), namlen = get_u32(b + 16, be);
        unsigned m = type / 1000, o = type / 100 % 10, p = type / 10 % 10, t = type % 10;
        if (type >= 2000 || (int)m != be || o != 0 || p > 5 || t > 2 || imagf > 1 || namlen < 2 ||
            namlen > 4096 || mrows > INT32_MAX || ncols > INT32_MAX)
            continue;
        if (n >= 20 + (size_t)namlen) {
            const unsigned char *name = b + 20;
            if (name[namlen - 1] != '\0' || !isalpha(name[0]))
                continue;
            int ok = 1;
            for (uint32_t k = 0; ok && k + 1 < namlen; k++)
                ok = name[k] >= 0x20 && name[k] < 0x7f;
            if (!ok)
                continue;
        } else if (n < 21 || !isalpha(b[20])) {
            continue;
        }
        static const unsigned size[6] = { 8, 4, 4, 2, 2, 1 };
        *bytes = 20 + (uint64_t)namlen + (uint64_t)mrows * ncols * size[p] * (imagf + 1);
        return 1;
    }
    return 0;
}

static int probe_mat(const gb_io_probe *p)
{
    if (header_version(p->head, p->n, NULL) != 0)
        return 1;
    uint64_t bytes;
    return v4_header(p->head, p->n, &bytes) && bytes <= (uint64_t)p->size;
}

/* ---- our own walk of a v4/v5 file's elements ---- */

typedef struct element {
    uint64_t offset, bytes;   /* where it starts, how many bytes it has in the file */
    int compressed;           /* v5 miCOMPRESSED */
    uint64_t data_bytes;      /* uncompressed v5 numeric: bytes of its real data, else 0 */
    int data_type;            /* uncompressed v5: the data's MAT_T_* (0 when not known) */
    uint64_t elements;        /* uncompressed v5: what its dimensions claim */
    int corrupt;              /* uncompressed v5: a part does not fit the variable */
    uint64_t data_at;         /* v5: where its real data starts in the payload */
    int cls;                  /* v5: its MAT_C_* class (0 when not known) */
    uint64_t inflated;        /* compressed v5: bytes of the miMATRIX inside (tag included) */
    int be;                   /* its byte order (v4: each matrix its own; v5: the file's) */
} element;

/* Read `n` bytes at `off`; 0 when short. */
static int read_at(FILE *fp, uint64_t off, unsigned char *buf, size_t n)
{
    return fseeko(fp, (off_t)off, SEEK_SET) == 0 && fread(buf, 1, n, fp) == n;
}

static int is_numeric_class(enum matio_classes c);

/* The start of a miMATRIX element's payload (after its 8-byte tag), `avail` bytes of
 * its `total`: array flags, dimensions, name, then the real data tag (a numeric
 * array) or the field name length and names (a struct). Fills e->elements, ->corrupt,
 * ->data_type/->data_bytes; what it cannot see is left to libmatio. These are the
 * sizes libmatio allocates from before it checks them against anything. */
static void matrix_parts(const unsigned char *buf, size_t avail, uint64_t total, int be, element *e)
{
    uint64_t pos = 0;
    unsigned cls = 0;
    uint32_t field_len = 0;
    for (int sub = 0; sub < 5 && pos + 8 <= avail; sub++) {
        const unsigned char *tag = buf + pos;
        uint32_t t = get_u32(tag, be), nb;
        uint64_t step, at;
        if (t >> 16) {          /* small element: type and size in 4 bytes, data in the next 4 */
            nb = t >> 16;
            t &= 0xffff;
            step = 8;
            at = pos + 4;
            if (nb > 4) {
                e->corrupt = 1;
                return;
            }
        } else {
            nb = get_u32(tag + 4, be);
            step = 8 + (((uint64_t)nb + 7) & ~(uint64_t)7);
            at = pos + 8;
        }
        if (pos + step > total && !(sub == 3 && cls != MAT_C_STRUCT && pos + 8 + nb <= total)) {
            e->corrupt = 1;     /* a part larger than its variable */
            return;
        }
        if (sub == 0) {
            if (t != MAT_T_UINT32 || nb != 8) {
                e->corrupt = 1; /* every variable starts with its 8 bytes of flags */
                return;
            }
            if (at + 8 > avail)
                return;
            cls = get_u32(buf + at, be) & 0xff;
            e->cls = (int)cls;
        } else if (sub == 1) {
            if (t != MAT_T_INT32 || nb % 4 != 0 || at + nb > avail)
                return;
            uint64_t count = 1;
            for (uint32_t k = 0; k < nb / 4; k++) {
                uint64_t dk = get_u32(buf + at + 4 * k, be);
                count = dk == 0 ? 0 : count > UINT64_MAX / dk ? UINT64_MAX : count * dk;
            }
            e->elements = count;
            /* every element takes a byte at least (a sparse matrix's zeros none) */
            if (count > total && cls != MAT_C_SPARSE) {
                e->corrupt = 1;
                return;
            }
        } else if (sub == 3 && cls == MAT_C_STRUCT) {
            if (t != MAT_T_INT32 || nb != 4 || at + 4 > avail)
                return;
            field_len = get_u32(buf + at, be);
        } else if (sub == 3) {
            if (is_numeric_class((enum matio_classes)cls)) {
                e->data_type = (int)t;
                e->data_bytes = nb;
                e->data_at = at;
            }
            return;
        } else if (sub == 4) {
            /* each field of each element is a miMATRIX of 8 bytes at least */
            uint64_t nfields = field_len ? nb / field_len : 0;
            if (field_len == 0 || (nfields > 0 && e->elements > total / 8 / nfields))
                e->corrupt = 1;
            return;
        }
        pos += step;
    }
}

/* The bytes of a variable's miMATRIX payload as nested_fits asks for them, always
 * forward (a tag, then the few bytes of data it announces): from the file (uncompressed:
 * a pread each), or from a zlib stream inflated as it goes (compressed), so that a
 * container is checked in memory of its tags' size, whatever its data's. */
typedef struct payload_src {
    FILE *fp;
    uint64_t base;            /* uncompressed: the payload's file offset */
    z_stream *z;              /* compressed: the element's stream, byte 0 its miMATRIX tag */
    uint64_t zin, zend;       /* file offsets: the next compressed byte, the element's end */
    unsigned char in[4096];
    unsigned char win[4096];  /* stream bytes [wstart, wend) */
    uint64_t wstart, wend;
} payload_src;

/* Up to `room` more stream bytes into dst: how many (0 at the end or on an error). */
static size_t payload_inflate(payload_src *s, unsigned char *dst, size_t room)
{
    for (;;) {
        if (s->z->avail_in == 0) {
            if (s->zin >= s->zend)
                return 0;
            size_t want = s->zend - s->zin < sizeof s->in ? (size_t)(s->zend - s->zin) : sizeof s->in;
            if (!read_at(s->fp, s->zin, s->in, want))
                return 0;
            s->zin += want;
            s->z->next_in = s->in;
            s->z->avail_in = (uInt)want;
        }
        s->z->next_out = dst;
        s->z->avail_out = (uInt)room;
        const int zr = inflate(s->z, Z_NO_FLUSH);
        const size_t made = room - s->z->avail_out;
        if (made > 0)
            return made;
        if (zr != Z_OK)
            return 0;
    }
}

/* n (<= 256) bytes at offset off, or NULL (short, corrupt, or behind the window) */
static const unsigned char *payload_get(payload_src *s, uint64_t off, size_t n)
{
    if (s->z == NULL)
        return read_at(s->fp, s->base + off, s->win, n) ? s->win : NULL;
    if (off < s->wstart)
        return NULL;
    if (off + n <= s->wend)
        return s->win + (off - s->wstart);
    if (off >= s->wend) {
        while (s->wend < off) {     /* skipped: the window is scratch */
            const uint64_t gap = off - s->wend;
            size_t made = payload_inflate(s, s->win, gap < sizeof s->win ? (size_t)gap : sizeof s->win);
            if (made == 0)
                return NULL;
            s->wend += made;
        }
        s->wstart = s->wend;
    } else {
        memmove(s->win, s->win + (off - s->wstart), (size_t)(s->wend - off));
        s->wstart = off;
    }
    while (s->wend < off + n) {
        const size_t used = (size_t)(s->wend - s->wstart);
        size_t made = payload_inflate(s, s->win + used, sizeof s->win - used);
        if (made == 0)
            return NULL;
        s->wend += made;
    }
    return s->win + (off - s->wstart);
}

/* Every part of a miMATRIX payload [base, base + total) of s, and of the variables
 * nested in it (the fields of a struct, the elements of a cell), fits where it is, and
 * no dimensions claim more elements (a struct: element x field tables) than the bytes
 * could hold. libmatio allocates from those numbers while it reads the variable's info. */
static int nested_fits(payload_src *s, uint64_t base, uint64_t total, int be, int depth)
{
    if (depth > 16)
        return 0;
    uint64_t pos = 0, elements = 1;
    unsigned cls = 0;
    uint32_t field_len = 0;
    for (int sub = 0; pos + 8 <= total; sub++) {
        const unsigned char *q = payload_get(s, base + pos, 8);
        if (q == NULL)
            return 0;
        uint32_t t = get_u32(q, be), nb;
        uint64_t step, at;
        if (t >> 16) {
            nb = t >> 16;
            t &= 0xffff;
            if (nb > 4)
                return 0;
            step = 8;
            at = pos + 4;
        } else {
            nb = get_u32(q + 4, be);
            step = 8 + (((uint64_t)nb + 7) & ~(uint64_t)7);
            at = pos + 8;
        }
        if (at + nb > total)
            return 0;
        if (sub == 0) {
            if (t != MAT_T_UINT32 || nb != 8 || (q = payload_get(s, base + at, 4)) == NULL)
                return 0;
            cls = get_u32(q, be) & 0xff;
            if (cls < MAT_C_CELL || cls > MAT_C_UINT64)
                return 1;       /* function handles, opaque objects: libmatio's own layout */
        } else if (sub == 1) {
            if (t != MAT_T_INT32 || nb % 4 != 0 || nb > 4 * 32 || (q = payload_get(s, base + at, nb)) == NULL)
                return 0;
            for (uint32_t k = 0; k < nb / 4; k++) {
                uint64_t dk = get_u32(q + 4 * k, be);
                elements = dk == 0 ? 0 : elements > UINT64_MAX / dk ? UINT64_MAX : elements * dk;
            }
            /* every element takes a byte at least, but a sparse matrix's zeros none */
            if (elements > total && cls != MAT_C_SPARSE)
                return 0;
        } else if (sub == 3 && (cls == MAT_C_STRUCT || cls == MAT_C_OBJECT) && t == MAT_T_INT32 && nb == 4) {
            if ((q = payload_get(s, base + at, 4)) == NULL)
                return 0;
            field_len = get_u32(q, be);
        } else if (sub == 4 && field_len > 0) {
            const uint64_t nfields = nb / field_len;
            if (nfields > 0 && elements > total / 8 / nfields)
                return 0;
        } else if (t == MAT_T_MATRIX && !nested_fits(s, base + at, nb, be, depth + 1)) {
            return 0;
        }
        pos += step;
    }
    return 1;
}

/* The first bytes of an uncompressed element's payload, from the file; a container's
 * nested variables checked through the file, a tag at a time. */
static void v5_plain_parts(FILE *fp, element *e, int be)
{
    unsigned char buf[4096];
    const uint64_t total = e->bytes - 8;
    const size_t want = total < sizeof buf ? (size_t)total : sizeof buf;
    if (!read_at(fp, e->offset + 8, buf, want))
        return;
    matrix_parts(buf, want, total, be, e);
    if (!e->corrupt && (e->cls == MAT_C_STRUCT || e->cls == MAT_C_CELL || e->cls == MAT_C_OBJECT)) {
        payload_src *s = calloc(1, sizeof *s);
        if (s == NULL)
            return;
        s->fp = fp;
        s->base = e->offset + 8;
        if (!nested_fits(s, 0, total, be, 0))
            e->corrupt = 1;
        free(s);
    }
}

/* The first bytes of a compressed element, inflated (zlib, as MATLAB writes it): the
 * miMATRIX inside, its size within what deflate can expand the element to; a container
 * of up to 256 MB inflated is checked through a stream (inflated to its end, a window
 * of 4 KB kept). */
static int v5_compressed_parts(FILE *fp, element *e, int be)
{
    unsigned char in[4096], out[4096 + 8];
    z_stream z;
    memset(&z, 0, sizeof z);
    if (inflateInit(&z) != Z_OK)
        return 0;
    uint64_t pos = e->offset + 8, end = e->offset + e->bytes;
    z.next_out = out;
    z.avail_out = sizeof out;
    int zr = Z_OK;
    while (z.avail_out > 0 && zr == Z_OK) {
        if (z.avail_in == 0) {
            if (pos >= end)
                break;
            size_t want = end - pos < sizeof in ? (size_t)(end - pos) : sizeof in;
            if (!read_at(fp, pos, in, want))
                break;
            pos += want;
            z.next_in = in;
            z.avail_in = (uInt)want;
        }
        zr = inflate(&z, Z_NO_FLUSH);
    }
    const size_t got = sizeof out - z.avail_out;
    inflateEnd(&z);
    if (got < 8 || (zr != Z_OK && zr != Z_STREAM_END)) {
        e->corrupt = 1;
        return 1;
    }
    const uint32_t type = get_u32(out, be), nb = get_u32(out + 4, be);
    if (type != MAT_T_MATRIX || (uint64_t)nb > e->bytes * MAX_INFLATE_RATIO) {
        e->corrupt = 1;
        return 1;
    }
    e->inflated = 8 + (uint64_t)nb;
    matrix_parts(out + 8, got - 8, nb, be, e);
    if (!e->corrupt && (e->cls == MAT_C_STRUCT || e->cls == MAT_C_CELL || e->cls == MAT_C_OBJECT) &&
        e->inflated <= ((uint64_t)1 << 28)) {
        payload_src *s = calloc(1, sizeof *s);
        z_stream *zs = calloc(1, sizeof *zs);
        if (s != NULL && zs != NULL && inflateInit(zs) == Z_OK) {
            s->fp = fp;
            s->z = zs;
            s->zin = e->offset + 8;
            s->zend = e->offset + e->bytes;
            if (!nested_fits(s, 8, nb, be, 0))   /* the payload: after the 8-byte tag */
                e->corrupt = 1;
            inflateEnd(zs);
        }
        free(zs);
        free(s);
    }
    return 1;
}

/* Where a v4 matrix's real data is (MathWorks, "MAT-File Format", level 4: a 20-byte
 * header, the name, then mrows x ncols values of precision P, column by column, in the
 * byte order M; the imaginary part, if any, after them), in the fields the v5 range
 * reads use: e->data_at + 8 bytes from the matrix's start. h holds a header v4_header
 * accepted. */
static void v4_parts(const unsigned char *h, element *e)
{
    static const int type[6] = { MAT_T_DOUBLE, MAT_T_SINGLE, MAT_T_INT32, MAT_T_INT16, MAT_T_UINT16,
                                 MAT_T_UINT8 };
    static const unsigned size[6] = { 8, 4, 4, 2, 2, 1 };
    const int be = get_u32(h, 0) >= 1000;   /* a little-endian MOPT is below 1000 */
    const uint32_t t = get_u32(h, be), mrows = get_u32(h + 4, be), ncols = get_u32(h + 8, be);
    const uint32_t imagf = get_u32(h + 12, be), namlen = get_u32(h + 16, be);
    const unsigned p = t / 10 % 10;
    e->be = be;
    if (t % 10 != 0 || imagf != 0 || p > 5)
        return;                 /* text, sparse, complex: never a channel */
    e->data_type = type[p];
    e->elements = (uint64_t)mrows * ncols;
    e->data_bytes = e->elements * size[p];
    e->data_at = 12 + (uint64_t)namlen;
    e->cls = MAT_C_DOUBLE;
}

/* The chain of elements after the 128-byte header (v5) or from byte 0 (v4). Every
 * element must fit in the file. */
static int walk_elements(const char *path, uint64_t size, int version, int be, element **out, size_t *n_out)
{
    FILE *fp = fopen(path, "rb");
    if (fp == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s'", path);
    element *el = NULL;
    size_t n = 0, cap = 0;
    int rc = GB_OK;
    uint64_t off = version == 4 ? 0 : 128;
    while (rc == GB_OK && off < size) {
        element e = { .offset = off };
        if (version == 4) {
            unsigned char h[20 + 4096];
            size_t want = size - off < sizeof h ? (size_t)(size - off) : sizeof h;
            if (!read_at(fp, off, h, want) || !v4_header(h, want, &e.bytes)) {
                rc = gb_error_set(GB_EDATA, "'%s': MAT v4 matrix %zu (at byte %llu) has no valid "
                                  "header (corrupt or truncated file)", path, n + 1,
                                  (unsigned long long)off);
                break;
            }
            v4_parts(h, &e);
        } else {
            unsigned char tag[8];
            if (size - off < 8) {
                /* MATLAB pads a file to 8 bytes at most: a short tail is not an element */
                break;
            }
            if (!read_at(fp, off, tag, 8)) {
                rc = gb_error_set(GB_EIO, "cannot read '%s'", path);
                break;
            }
            uint32_t type = get_u32(tag, be), nb = get_u32(tag + 4, be);
            if (type != MAT_T_MATRIX && type != MAT_T_COMPRESSED) {
                rc = gb_error_set(GB_EDATA, "'%s': element %zu (at byte %llu) is of type %u, not a "
                                  "variable (corrupt file)", path, n + 1, (unsigned long long)off, type);
                break;
            }
            e.compressed = type == MAT_T_COMPRESSED;
            e.be = be;
            e.bytes = 8 + (uint64_t)nb;
            if (!e.compressed)
                e.bytes = (e.bytes + 7) & ~(uint64_t)7;
        }
        if (e.bytes > size - off) {
            rc = gb_error_set(GB_EDATA, "'%s' is truncated: variable %zu (at byte %llu) needs %llu "
                              "bytes, the file has %llu after it", path, n + 1, (unsigned long long)off,
                              (unsigned long long)e.bytes, (unsigned long long)(size - off));
            break;
        }
        if (version == 5) {
            /* refused here, before libmatio allocates what the parts claim */
            if (e.compressed)
                v5_compressed_parts(fp, &e, be);
            else
                v5_plain_parts(fp, &e, be);
            if (e.corrupt) {
                rc = gb_error_set(GB_EDATA, "'%s': variable %zu (at byte %llu) is corrupt: %s", path, n + 1,
                                  (unsigned long long)off, e.compressed ? "its compressed header does not "
                                  "inflate to a variable that fits" : "a part of it claims more bytes than "
                                  "the variable has");
                break;
            }
        }
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 16;
            element *g = n >= MAX_VARS ? NULL : realloc(el, nc * sizeof *g);
            if (g == NULL) {
                rc = n >= MAX_VARS ? gb_error_set(GB_EDATA, "'%s': more than %d variables", path, MAX_VARS)
                                   : gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            el = g;
            cap = nc;
        }
        el[n++] = e;
        off += e.bytes;
    }
    fclose(fp);
    if (rc != GB_OK) {
        free(el);
        return rc;
    }
    *out = el;
    *n_out = n;
    return GB_OK;
}

/* ---- variables ---- */

static int is_numeric_class(enum matio_classes c)
{
    return c >= MAT_C_DOUBLE && c <= MAT_C_UINT64;
}

static size_t class_size(enum matio_classes c)
{
    switch (c) {
    case MAT_C_DOUBLE: case MAT_C_INT64: case MAT_C_UINT64: return 8;
    case MAT_C_SINGLE: case MAT_C_INT32: case MAT_C_UINT32: return 4;
    case MAT_C_INT16: case MAT_C_UINT16: return 2;
    default: return 1;
    }
}

/* out[k] = data[off + k * stride] of a variable of class c, as doubles. */
static void to_double(const void *data, enum matio_classes c, size_t off, size_t stride, double *out, size_t n)
{
#define CONVERT(T) do { const T *x = (const T *)data + off; \
        for (size_t k = 0; k < n; k++) out[k] = (double)x[k * stride]; } while (0)
    switch (c) {
    case MAT_C_DOUBLE: CONVERT(double); break;
    case MAT_C_SINGLE: CONVERT(float); break;
    case MAT_C_INT8: CONVERT(int8_t); break;
    case MAT_C_UINT8: CONVERT(uint8_t); break;
    case MAT_C_INT16: CONVERT(int16_t); break;
    case MAT_C_UINT16: CONVERT(uint16_t); break;
    case MAT_C_INT32: CONVERT(int32_t); break;
    case MAT_C_UINT32: CONVERT(uint32_t); break;
    case MAT_C_INT64: CONVERT(int64_t); break;
    case MAT_C_UINT64: CONVERT(uint64_t); break;
    default: for (size_t k = 0; k < n; k++) out[k] = NAN; break;
    }
#undef CONVERT
}

static size_t numel(const matvar_t *v)
{
    size_t n = 1;
    for (int k = 0; k < v->rank; k++) {
        if (v->dims[k] != 0 && n > SIZE_MAX / v->dims[k])
            return SIZE_MAX;
        n *= v->dims[k];
    }
    return v->rank > 0 ? n : 0;
}

static int is_real_numeric(const matvar_t *v)
{
    return v != NULL && is_numeric_class(v->class_type) && !v->isComplex && v->rank == 2;
}

static int is_vector(const matvar_t *v)
{
    return is_real_numeric(v) && (v->dims[0] == 1 || v->dims[1] == 1) && numel(v) >= 2;
}

static int is_scalar(const matvar_t *v)
{
    return is_real_numeric(v) && numel(v) == 1;
}

static int is_char_row(const matvar_t *v)
{
    return v != NULL && v->class_type == MAT_C_CHAR && v->rank == 2 && (v->dims[0] == 1 || numel(v) == 0);
}

static int name_in(const char *name, const char *const *list)
{
    for (size_t k = 0; list[k] != NULL; k++)
        if (strcmp(name, list[k]) == 0)
            return 1;
    return 0;
}

static const char *const RATE_NAMES[] = { "fs", "Fs", "FS", "sample_rate", "samplerate", "SampleRate",
                                          "sampling_rate", "SamplingRate", "sample_rate_hz", "rate", NULL };
static const char *const DT_NAMES[] = { "dt", "Dt", "DT", "increment", "Increment", "x_increment",
                                        "wf_increment", "sample_interval", NULL };
/* a vendor's header struct (no data field) may hold the rate of the bare vectors beside
 * it: these names too (penway/Gear0's Head_1 has SampFreq and XInc) */
static const char *const HEADER_RATE_NAMES[] = { "SampFreq", "SampleFreq", "SamplingFrequency",
                                                 "SampleFrequency", "sampling_frequency", NULL };
static const char *const HEADER_DT_NAMES[] = { "XInc", "XIncrement", "xinc", "x_inc", NULL };
static const char *const TIME_NAMES[] = { "t", "time", "Time", "T", NULL };
static const char *const DATA_FIELDS[] = { "data", "values", "y", "Data", "Values", "Y", "signal", NULL };
static const char *const UNIT_NAMES[] = { "unit", "units", "Unit", "Units", NULL };
static const char *const PPR_NAMES[] = { "ppr", "PPR", NULL };
/* the two variables of a v4 file's checksum (checksum.h), not metadata */
static const char *const MAT4_SUM_NAMES[] = { GB_IO_MAT4_SUM_ANNOUNCE, GB_IO_MAT4_SUM_NAME, NULL };

/* ---- the reader ---- */

typedef struct mchan {
    gb_channel info;
    matvar_t *v;         /* the variable that holds it: top-level or a struct field */
    size_t top;          /* its top-level variable */
    size_t col;          /* index along the split side (0 for a vector) */
    int rows;            /* 1: a row of a k x N matrix (strided), 0: a column or a vector */
    int stream;          /* read ranges with Mat_VarReadData */
    double *cache;       /* the whole channel, when not streamed */
    const double *fixed; /* a timetable variable decoded from the subsystem (reader-owned) */
    char *name, *unit;
    /* v7.3 vectors stored as HDF5 chunks of LE floats, deflated or not: decoded here
     * chunk by chunk (libdeflate), as our own HDF5 reader does; anything else through
     * libmatio */
    int direct;          /* 0 not tried, 1 direct, -1 through libmatio */
    hid_t dset;
    int long_dim;        /* the HDF5 dimension along the samples (0 or 1) */
    size_t chunk, elem;  /* samples per chunk, bytes per sample (4 or 8) */
    int deflated;
    unsigned char *plain;   /* the chunk decoded last */
    size_t plain_k;
    /* v5 top-level vectors and columns of real numeric variables, read by range here
     * (v5_range): uncompressed by pread of their data element, compressed by a zlib
     * stream of their own kept where the last read stopped */
    int v5;              /* 0 not tried, 1 by range, -1 whole (the cache) */
    z_stream *z;
    unsigned char *zbuf; /* [V5_PIECE]: its compressed input (the stream points into it) */
    uint64_t zpos, zin;  /* plain bytes given out; compressed bytes fed in */
    int zend;            /* the stream reached its end (adler-32 checked) */
    /* rows of a k x N matrix: the first row channel (the lead) holds the matrix's
     * cache of two blocks of frames and its stream (see ROW_BLOCK_BYTES) */
    size_t lead;         /* index of the lead in r->ch */
    unsigned char *rblk[2];
    size_t rfirst[2];    /* first frame of each block, SIZE_MAX empty */
    size_t rframes;      /* frames a block */
    int rlast;           /* the block used last */
    /* a v5 struct's data field, located by struct_fields: its real data at plain byte
     * fat of the struct's element (0: not located), of MAT type fdtype */
    uint64_t fat;
    int fdtype;
} mchan;

typedef struct mat_reader {
    gb_io_reader base;
    char *path;
    mat_t *mat;
    int version;         /* 4, 5, 73 */
    int big_endian;      /* v5: the file's byte order */
    int locked;          /* v7.3: every libmatio call under the HDF5 lock */
    int mat4_sum;        /* v4: ours, its checksum verified (its two variables are not metadata) */
    matvar_t **top;
    size_t n_top;
    unsigned char *struct_read;   /* [n_top]: a struct's fields have their data */
    unsigned char *consumed;      /* [n_top]: its data read into caches and dropped */
    element *el;         /* v4/v5: the element of each top variable */
    size_t n_el;
    mchan *ch;
    size_t n_ch;
    gb_channel *infos;
    hid_t h5;            /* v7.3: our own HDF5 handle for the direct chunk reads */
    off_t file_size;
    int fd;              /* v5 range reads (-1 until the first) */
    unsigned char *v5buf;   /* [V5_PIECE]: raw data of an uncompressed range */
    unsigned char *v5out;   /* [V5_PIECE]: inflated bytes of a range */
    unsigned char *raw;  /* a stored chunk */
    size_t raw_cap;
    struct libdeflate_decompressor *inflater;
    uint64_t subsys_offset;       /* v5: the header's subsystem offset, 0 if none */
    gb_mat_table *tt;             /* the timetables decoded from the subsystem */
    size_t n_tt;
    /* metadata found at open, added by meta() */
    char **meta_keys, **meta_strs;
    double *meta_nums;
    int *meta_is_num;
    size_t n_meta;
} mat_reader;

static void lock(const mat_reader *r)
{
    if (r->locked)
        gb_io_hdf5_lock();
    log_clear();
}

static void unlock(const mat_reader *r)
{
    if (r->locked)
        gb_io_hdf5_unlock();
}

static void reader_free(mat_reader *r)
{
    if (r == NULL)
        return;
    lock(r);
    for (size_t i = 0; i < r->n_ch; i++)
        if (r->ch[i].direct == 1)
            H5Dclose(r->ch[i].dset);
    if (r->h5 >= 0)
        H5Fclose(r->h5);
    for (size_t i = 0; i < r->n_top; i++)
        Mat_VarFree(r->top[i]);
    if (r->mat != NULL)
        Mat_Close(r->mat);
    unlock(r);
    free(r->raw);
    if (r->inflater != NULL)
        libdeflate_free_decompressor(r->inflater);
    if (r->fd >= 0)
        close(r->fd);
    free(r->v5buf);
    free(r->v5out);
    for (size_t i = 0; i < r->n_ch; i++) {
        if (r->ch[i].z != NULL) {
            inflateEnd(r->ch[i].z);
            free(r->ch[i].z);
        }
        free(r->ch[i].zbuf);
        free(r->ch[i].rblk[0]);
        free(r->ch[i].rblk[1]);
        free(r->ch[i].plain);
        free(r->ch[i].cache);
        free(r->ch[i].name);
        free(r->ch[i].unit);
    }
    for (size_t i = 0; i < r->n_meta; i++) {
        free(r->meta_keys[i]);
        free(r->meta_strs[i]);
    }
    gb_mat_tables_free(r->tt, r->n_tt);
    free(r->meta_keys);
    free(r->meta_strs);
    free(r->meta_nums);
    free(r->meta_is_num);
    free(r->ch);
    free(r->infos);
    free(r->top);
    free(r->struct_read);
    free(r->consumed);
    free(r->el);
    free(r->path);
    free(r);
}

/* Data of a small variable (a scalar, a string, a struct) read whole; r locked. */
static int read_all(mat_reader *r, matvar_t *v, const char *what)
{
    if (v->data != NULL)
        return GB_OK;
    /* libmatio (and HDF5 under it) allocate what the dimensions claim */
    const size_t n = numel(v);
    if (n == SIZE_MAX || (uint64_t)n / MAX_INFLATE_RATIO > (uint64_t)r->file_size)
        return gb_error_set(GB_EDATA, "'%s': variable '%s' claims more elements than the file could hold "
                            "(corrupt)", r->path, what);
    mat_log_critical = 0;
    int err = Mat_VarReadDataAll(r->mat, v);
    if (err != 0 || mat_log_critical || (v->data == NULL && numel(v) > 0 && v->class_type != MAT_C_STRUCT))
        return gb_error_set(GB_EDATA, "'%s': cannot read variable '%s': %s", r->path, what, log_text());
    return GB_OK;
}

/* Top variable i with its data (a struct: every field's); r locked. */
static int read_top(mat_reader *r, size_t i)
{
    matvar_t *v = r->top[i];
    if (v->class_type != MAT_C_STRUCT)
        return read_all(r, v, v->name ? v->name : "?");
    if (r->struct_read[i])
        return GB_OK;
    const size_t n = numel(v);
    if (n == SIZE_MAX || (uint64_t)n / MAX_INFLATE_RATIO > (uint64_t)r->file_size)
        return gb_error_set(GB_EDATA, "'%s': struct '%s' claims more elements than the file could hold "
                            "(corrupt)", r->path, v->name);
    mat_log_critical = 0;
    int err = Mat_VarReadDataAll(r->mat, v);
    if (err != 0 || mat_log_critical)
        return gb_error_set(GB_EDATA, "'%s': cannot read struct '%s': %s", r->path, v->name, log_text());
    r->struct_read[i] = 1;
    return GB_OK;
}

/* A scalar's value as a double; r locked. */
static int scalar_value(mat_reader *r, matvar_t *v, const char *what, double *x)
{
    int rc = read_all(r, v, what);
    if (rc != GB_OK)
        return rc;
    if (v->data == NULL)
        return gb_error_set(GB_EDATA, "'%s': variable '%s' has no value", r->path, what);
    to_double(v->data, v->class_type, 0, 1, x, 1);
    return GB_OK;
}

/* A char row as a malloc'd UTF-8-ish string (bytes kept, UTF-16 code units above
 * 0x7f replaced by '?'); r locked. */
static int char_value(mat_reader *r, matvar_t *v, const char *what, char **out)
{
    int rc = read_all(r, v, what);
    if (rc != GB_OK)
        return rc;
    size_t n = numel(v);
    char *s = malloc(n + 1);
    if (s == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t es = n ? v->nbytes / n : 1;
    for (size_t k = 0; k < n; k++) {
        unsigned c;
        if (es == 2)
            c = ((const uint16_t *)v->data)[k];
        else if (es == 4)
            c = ((const uint32_t *)v->data)[k];
        else if (es == 8)
            c = (unsigned)((const double *)v->data)[k];
        else
            c = ((const unsigned char *)v->data)[k];
        s[k] = c == 0 ? ' ' : c < 0x80 || es == 1 ? (char)c : '?';
    }
    s[n] = '\0';
    /* MATLAB pads char matrices with blanks */
    while (n > 0 && s[n - 1] == ' ')
        s[--n] = '\0';
    *out = s;
    return GB_OK;
}

static int add_meta(mat_reader *r, const char *key, int is_num, double x, const char *s)
{
    size_t n = r->n_meta + 1;
    char **k = realloc(r->meta_keys, n * sizeof *k);
    if (k != NULL) r->meta_keys = k;
    char **st = realloc(r->meta_strs, n * sizeof *st);
    if (st != NULL) r->meta_strs = st;
    double *nu = realloc(r->meta_nums, n * sizeof *nu);
    if (nu != NULL) r->meta_nums = nu;
    int *in = realloc(r->meta_is_num, n * sizeof *in);
    if (in != NULL) r->meta_is_num = in;
    if (k == NULL || st == NULL || nu == NULL || in == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    r->meta_keys[r->n_meta] = strdup(key);
    r->meta_strs[r->n_meta] = s != NULL ? strdup(s) : NULL;
    r->meta_nums[r->n_meta] = x;
    r->meta_is_num[r->n_meta] = is_num;
    r->n_meta++;
    if (r->meta_keys[r->n_meta - 1] == NULL || (s != NULL && r->meta_strs[r->n_meta - 1] == NULL))
        return gb_error_set(GB_ENOMEM, "out of memory");
    return GB_OK;
}

/* The top variable called `name` (the last of that name, as MATLAB's load keeps it),
 * or NULL. */
static matvar_t *find_top(const mat_reader *r, const char *name, size_t *index)
{
    for (size_t i = r->n_top; i-- > 0;)
        if (r->top[i]->name != NULL && strcmp(r->top[i]->name, name) == 0) {
            if (index != NULL)
                *index = i;
            return r->top[i];
        }
    return NULL;
}

/* `NAME` + suffix among the top variables. */
static matvar_t *find_suffixed(const mat_reader *r, const char *name, const char *suffix, size_t *index)
{
    char key[512];
    if ((size_t)snprintf(key, sizeof key, "%s%s", name, suffix) >= sizeof key)
        return NULL;
    return find_top(r, key, index);
}

/* A rate in Hz from a value that is a rate or (dt != 0) an interval. */
static int check_rate(const mat_reader *r, const char *what, double x, int is_dt, double *rate)
{
    double fs = is_dt ? 1.0 / x : x;
    if (!(fs > 0.0) || !isfinite(fs) || fs > 1e12)
        return gb_error_set(GB_EDATA, "'%s': '%s' = %g does not give a sample rate in (0, 1e12] Hz",
                            r->path, what, x);
    *rate = fs;
    return GB_OK;
}

static int check_ppr(const mat_reader *r, const char *what, double x, int *ppr)
{
    if (!(x >= 0.0) || x > 1e6 || x != floor(x))
        return gb_error_set(GB_EDATA, "'%s': '%s' = %g is not a pulse count (an integer >= 0)", r->path,
                            what, x);
    *ppr = (int)x;
    return GB_OK;
}

/* Can channel c be read chunk by chunk (v7.3, a top-level vector of LE floats in
 * chunks, deflate the only filter)? Sets c->direct; r locked. */
static void direct_open(mat_reader *r, mchan *c)
{
    c->direct = -1;
#if H5_VERSION_GE(1, 10, 3)
    const uint16_t probe = 1;
    unsigned char little;
    memcpy(&little, &probe, 1);
    if (r->version != 73 || c->v != r->top[c->top] || !is_vector(c->v) || little != 1)
        return;
    if (r->h5 < 0 && (r->h5 = H5Fopen(r->path, H5F_ACC_RDONLY, H5P_DEFAULT)) < 0) {
        H5Eclear2(H5E_DEFAULT);
        return;
    }
    hid_t d = H5Dopen2(r->h5, c->v->name, H5P_DEFAULT);
    if (d < 0) {
        H5Eclear2(H5E_DEFAULT);
        return;
    }
    hid_t type = H5Dget_type(d), space = H5Dget_space(d), dcpl = H5Dget_create_plist(d);
    size_t elem = 0;
    if (type >= 0 && H5Tequal(type, H5T_IEEE_F64LE) > 0)
        elem = 8;
    else if (type >= 0 && H5Tequal(type, H5T_IEEE_F32LE) > 0)
        elem = 4;
    hsize_t dims[2] = { 0, 0 }, chunk[2] = { 0, 0 };
    /* HDF5 allocates a whole chunk to read any part of it: a chunk larger than the
     * file could inflate to is corrupt, and refused before HDF5 tries */
    const size_t tsize = type >= 0 ? H5Tget_size(type) : 0;
    if (dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_chunk(dcpl, 2, chunk) == 2) {
        const double bytes = (double)chunk[0] * (double)chunk[1] * (double)(tsize ? tsize : 1);
        if (bytes > 1048576.0 && bytes > (double)r->file_size * MAX_INFLATE_RATIO)
            c->direct = -2;
    }
    int ok = c->direct == -1 && elem != 0 && space >= 0 && H5Sget_simple_extent_ndims(space) == 2 &&
             H5Sget_simple_extent_dims(space, dims, NULL) == 2 && dcpl >= 0 &&
             H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_chunk(dcpl, 2, chunk) == 2;
    const int long_dim = dims[0] == 1 ? 1 : 0;
    ok = ok && dims[1 - long_dim] == 1 && dims[long_dim] == c->info.length && chunk[1 - long_dim] == 1 &&
         chunk[long_dim] > 0 && chunk[long_dim] <= ((hsize_t)1 << 24);
    int nf = ok ? H5Pget_nfilters(dcpl) : -1, deflated = 0;
    ok = ok && nf >= 0 && nf <= 1;
    if (ok && nf == 1) {
        unsigned flags = 0, cd[8];
        size_t ncd = 8;
        char fname[64];
        ok = H5Pget_filter2(dcpl, 0, &flags, &ncd, cd, sizeof fname, fname, NULL) == H5Z_FILTER_DEFLATE;
        deflated = 1;
    }
    if (type >= 0) H5Tclose(type);
    if (space >= 0) H5Sclose(space);
    if (dcpl >= 0) H5Pclose(dcpl);
    if (ok && deflated && r->inflater == NULL)
        ok = (r->inflater = libdeflate_alloc_decompressor()) != NULL;
    if (!ok) {
        H5Dclose(d);
        H5Eclear2(H5E_DEFAULT);
        return;
    }
    c->dset = d;
    c->long_dim = long_dim;
    c->chunk = (size_t)chunk[long_dim];
    c->elem = elem;
    c->deflated = deflated;
    c->plain_k = SIZE_MAX;
    c->direct = 1;
#else
    (void)r;
#endif
}

#if H5_VERSION_GE(1, 10, 3)
/* Chunk k of c as stored, into r->raw (*stored bytes, *mask its skipped filters): 1, 0
 * when HDF5 cannot say where it is or hand it over (libmatio then reads it and says
 * what is wrong), -1 when its index entry alone proves it corrupt (not stored: MATLAB
 * and libmatio write every chunk; or a stored size the file or the chunk cannot hold). */
static int fetch_chunk(mat_reader *r, mchan *c, size_t k, hsize_t *stored, uint32_t *mask)
{
    const size_t plain_bytes = c->chunk * c->elem;
    hsize_t off[2] = { 0, 0 };
    off[c->long_dim] = (hsize_t)(k * c->chunk);
    *stored = 0;
    *mask = 0;
    if (H5Dget_chunk_storage_size(c->dset, off, stored) < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    if (*stored == 0 || *stored > (hsize_t)r->file_size || *stored > (hsize_t)plain_bytes + plain_bytes / 8 + 1024)
        return -1;
    if (r->raw_cap < *stored) {
        unsigned char *g = realloc(r->raw, (size_t)*stored);
        if (g == NULL)
            return 0;
        r->raw = g;
        r->raw_cap = (size_t)*stored;
    }
    if (H5Dread_chunk(c->dset, H5P_DEFAULT, off, mask, r->raw) < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    return 1;
}
#endif

/* Decode chunk k of c into c->plain: 1, or 0 when HDF5 cannot say where it is
 * (libmatio reads it), -1 when it is corrupt (not stored, its stored size impossible,
 * its deflate stream or checksum bad). */
static int direct_chunk(mat_reader *r, mchan *c, size_t k)
{
#if H5_VERSION_GE(1, 10, 3)
    const size_t plain_bytes = c->chunk * c->elem;
    c->plain_k = SIZE_MAX;
    if (c->plain == NULL && (c->plain = malloc(plain_bytes)) == NULL)
        return 0;
    hsize_t stored;
    uint32_t mask;
    const int got_chunk = fetch_chunk(r, c, k, &stored, &mask);
    if (got_chunk != 1)
        return got_chunk;
    if (c->deflated && !(mask & 1u)) {
        size_t got = 0;
        if (libdeflate_zlib_decompress(r->inflater, r->raw, (size_t)stored, c->plain, plain_bytes, &got) !=
                LIBDEFLATE_SUCCESS || got != plain_bytes)
            return -1;
    } else {
        if (stored != plain_bytes)
            return -1;
        memcpy(c->plain, r->raw, plain_bytes);
    }
    c->plain_k = k;
    return 1;
#else
    (void)r; (void)c; (void)k;
    return 0;
#endif
}

static int stream_range(mat_reader *r, mchan *c, size_t o, double *out, size_t len);

/* [o, o + len) of a direct channel, chunk by chunk; a chunk that cannot be decoded
 * here goes through libmatio (which reports what is wrong with it). */
static int direct_range(mat_reader *r, mchan *c, size_t o, double *out, size_t len)
{
    while (len > 0) {
        const size_t k = o / c->chunk, first = o - k * c->chunk;
        const size_t m = c->chunk - first < len ? c->chunk - first : len;
        int got = k == c->plain_k ? 1 : direct_chunk(r, c, k);
        if (got < 0)
            return gb_error_set(GB_EDATA, "'%s': channel '%s': chunk %zu (samples %zu to %zu) is corrupt", r->path,
                                c->info.name, k, k * c->chunk, (k + 1) * c->chunk);
        if (got > 0) {
            if (c->elem == 8) {
                memcpy(out, c->plain + first * 8, m * 8);
            } else {
                const unsigned char *p = c->plain + first * 4;
                for (size_t j = 0; j < m; j++) {
                    float f;
                    memcpy(&f, p + 4 * j, 4);
                    out[j] = (double)f;
                }
            }
        } else {
            c->direct = -1;
            int rc = stream_range(r, c, o, out, m);
            c->direct = 1;
            if (rc != GB_OK)
                return rc;
        }
        o += m;
        out += m;
        len -= m;
    }
    return GB_OK;
}

/* Read [o, o + len) of channel c straight from the file; r locked. */
static int stream_range(mat_reader *r, mchan *c, size_t o, double *out, size_t len)
{
    matvar_t *v = c->v;
    if (c->direct == 0)
        direct_open(r, c);
    if (c->direct == 1)
        return direct_range(r, c, o, out, len);
    if (c->direct == -2)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' is stored in chunks larger than the file could "
                            "hold (corrupt)", r->path, c->info.name);
    int start[2], stride[2] = { 1, 1 }, edge[2];
    if (o + len > (size_t)INT_MAX)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' is longer than libmatio reads (2^31 samples)",
                            r->path, c->info.name);
    if (v->dims[0] == 1 && v->dims[1] != 1) {           /* a row vector */
        start[0] = 0; start[1] = (int)o; edge[0] = 1; edge[1] = (int)len;
    } else if (v->dims[1] == 1) {                      /* a column vector */
        start[0] = (int)o; start[1] = 0; edge[0] = (int)len; edge[1] = 1;
    } else if (c->rows) {                              /* row `col` of k x N */
        start[0] = (int)c->col; start[1] = (int)o; edge[0] = 1; edge[1] = (int)len;
    } else {                                           /* column `col` of N x k */
        start[0] = (int)o; start[1] = (int)c->col; edge[0] = (int)len; edge[1] = 1;
    }
    enum matio_classes cls = v->class_type;
    v->class_type = MAT_C_DOUBLE;   /* libmatio converts to the class it is told */
    mat_log_critical = 0;
    int err = Mat_VarReadData(r->mat, v, out, start, stride, edge);
    v->class_type = cls;
    if (err != 0 || mat_log_critical)
        return gb_error_set(GB_EDATA, "'%s': cannot read channel '%s' (samples %zu to %zu): %s", r->path,
                            c->info.name, o, o + len, log_text());
    return GB_OK;
}

/* out[k] = element off + k * stride of raw data of MAT type `type` in byte order be. */
static int raw_to_double(const unsigned char *p, int type, int be, size_t off, size_t stride, double *out, size_t n)
{
    const size_t es = Mat_SizeOf((enum matio_types)type);
    if (es == 0 || es > 8)
        return 0;
    const uint16_t probe = 1;
    unsigned char little;
    memcpy(&little, &probe, 1);
    const int swap = be == (little == 1);
    for (size_t k = 0; k < n; k++) {
        const unsigned char *q = p + (off + k * stride) * es;
        unsigned char b[8];
        for (size_t j = 0; j < es; j++)
            b[j] = swap ? q[es - 1 - j] : q[j];
        switch (type) {
        case MAT_T_DOUBLE: { double x; memcpy(&x, b, 8); out[k] = x; break; }
        case MAT_T_SINGLE: { float x; memcpy(&x, b, 4); out[k] = (double)x; break; }
        case MAT_T_INT8: out[k] = (double)(int8_t)b[0]; break;
        case MAT_T_UINT8: out[k] = (double)b[0]; break;
        case MAT_T_INT16: { int16_t x; memcpy(&x, b, 2); out[k] = x; break; }
        case MAT_T_UINT16: { uint16_t x; memcpy(&x, b, 2); out[k] = x; break; }
        case MAT_T_INT32: { int32_t x; memcpy(&x, b, 4); out[k] = x; break; }
        case MAT_T_UINT32: { uint32_t x; memcpy(&x, b, 4); out[k] = x; break; }
        case MAT_T_INT64: { int64_t x; memcpy(&x, b, 8); out[k] = (double)x; break; }
        case MAT_T_UINT64: { uint64_t x; memcpy(&x, b, 8); out[k] = (double)x; break; }
        default: return 0;
        }
    }
    return 1;
}

/* A compressed v5 numeric variable inflated whole by libdeflate (about three times
 * zlib's speed, and its adler32 checked: a corrupt stream is refused, never read
 * short) and converted into the caches of its channels. 1 done, 0 not this layout
 * (libmatio reads it), -1 failed (error set). */
static int inflate_whole(mat_reader *r, mchan *c)
{
    if (r->version != 5 || r->el == NULL || c->v != r->top[c->top])
        return 0;
    const element *e = &r->el[c->top];
    const matvar_t *v = c->v;
    const size_t n = numel(v);
    const size_t es = e->data_type > 0 ? Mat_SizeOf((enum matio_types)e->data_type) : 0;
    if (!e->compressed || e->inflated == 0 || e->data_at == 0 || es == 0 || !is_real_numeric(v) ||
        e->data_bytes / es < n || e->inflated > ((uint64_t)1 << 40))
        return 0;
    if (r->inflater == NULL && (r->inflater = libdeflate_alloc_decompressor()) == NULL)
        return 0;
    const size_t zbytes = (size_t)(e->bytes - 8), plain = (size_t)e->inflated;
    unsigned char *z = malloc(zbytes ? zbytes : 1), *out = gb_big_alloc(plain);
    FILE *fp = fopen(r->path, "rb");
    int rc = z != NULL && out != NULL && fp != NULL && read_at(fp, e->offset + 8, z, zbytes) ? 1 : 0;
    if (fp != NULL)
        fclose(fp);
    size_t got = 0;
    enum libdeflate_result lr = rc ? libdeflate_zlib_decompress(r->inflater, z, zbytes, out, plain, &got)
                                   : LIBDEFLATE_BAD_DATA;
    free(z);
    if (rc && lr == LIBDEFLATE_INSUFFICIENT_SPACE) {
        rc = 0;                  /* more than the element says: libmatio's business */
    } else if (rc && (lr != LIBDEFLATE_SUCCESS || got != plain)) {
        rc = -1;
        gb_error_set(GB_EDATA, "'%s': compressed variable '%s' is corrupt (its deflate stream or checksum is "
                     "bad)", r->path, v->name);
    }
    const unsigned char *data = out != NULL ? out + 8 + e->data_at : NULL;
    if (rc == 1 && 8 + e->data_at + (uint64_t)n * es > plain)
        rc = 0;
    for (size_t i = 0; rc == 1 && i < r->n_ch; i++) {
        mchan *d = &r->ch[i];
        if (d->v != v || d->cache != NULL)
            continue;
        const size_t len = d->info.length;
        if ((d->cache = gb_big_alloc(len * sizeof(double))) == NULL) {
            rc = -1;
            gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)", d->info.name, len);
        } else if (v->dims[0] == 1 || v->dims[1] == 1) {
            raw_to_double(data, e->data_type, r->big_endian, 0, 1, d->cache, len);
        } else if (d->rows) {
            raw_to_double(data, e->data_type, r->big_endian, d->col, v->dims[0], d->cache, len);
        } else {
            raw_to_double(data, e->data_type, r->big_endian, d->col * v->dims[0], 1, d->cache, len);
        }
    }
    free(out);
    return rc;
}

/* The info of the index-th variable of the file (0-based, in libmatio's order, that of
 * r->top), read again from the start; NULL when the file ends before it. */
static matvar_t *read_info_at(mat_t *mat, size_t index)
{
    if (Mat_Rewind(mat) != 0)
        return NULL;
    matvar_t *v = NULL;
    for (size_t k = 0; k <= index; k++) {
        Mat_VarFree(v);
        if ((v = Mat_VarReadNextInfo(mat)) == NULL)
            return NULL;
    }
    return v;
}

/* Fill the cache of every channel of c's variable that has none; r locked. */
static int fill_caches(mat_reader *r, mchan *c)
{
    int fast = inflate_whole(r, c);
    if (fast != 0)
        return fast > 0 ? GB_OK : gb_error_code();
    matvar_t *top = r->top[c->top];
    if (r->consumed[c->top]) {
        /* read before and its data dropped: libmatio inflates a variable once per
         * info, so the info is read again, by its place in the file, not by its name
         * (Mat_VarReadInfo finds the first variable of that name: a file that saves a
         * name twice would give the other copy's samples) */
        matvar_t *again = read_info_at(r->mat, c->top);
        if (again != NULL && strcmp(again->name != NULL ? again->name : "", top->name != NULL ? top->name : "") != 0) {
            Mat_VarFree(again);
            again = NULL;
        }
        if (again == NULL)
            return gb_error_set(GB_EDATA, "'%s': cannot read channel '%s' again: %s", r->path, c->info.name,
                                log_text());
        for (size_t i = 0; i < r->n_ch; i++)
            if (r->ch[i].v == top)
                r->ch[i].v = again;
        Mat_VarFree(top);
        r->top[c->top] = top = again;
        r->consumed[c->top] = 0;
    }
    matvar_t *v = c->v;
    int rc = read_top(r, c->top);
    if (rc != GB_OK)
        return rc;
    if (v->data == NULL || v->nbytes < numel(v) * class_size(v->class_type))
        return gb_error_set(GB_EDATA, "'%s': cannot read channel '%s': %s", r->path, c->info.name,
                            log_text());
    for (size_t i = 0; i < r->n_ch; i++) {
        mchan *d = &r->ch[i];
        if (d->v != v || d->cache != NULL)
            continue;
        const size_t n = d->info.length;
        d->cache = gb_big_alloc(n * sizeof(double));
        if (d->cache == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)", d->info.name, n);
        if (v->dims[0] == 1 || v->dims[1] == 1)
            to_double(v->data, v->class_type, 0, 1, d->cache, n);
        else if (d->rows)
            to_double(v->data, v->class_type, d->col, v->dims[0], d->cache, n);
        else
            to_double(v->data, v->class_type, d->col * v->dims[0], 1, d->cache, n);
    }
    /* a top-level variable's raw data is no longer needed: its channels have it */
    if (v == top) {
        free(top->data);
        top->data = NULL;
        r->consumed[c->top] = 1;
    }
    return GB_OK;
}

/* ---- v4 and v5 by range ---- */

enum { V5_PIECE = 1 << 16 };
/* Rows of a k x N matrix: the samples of one row are k elements apart, so a range is
 * read as the span of whole frames (the k values of one sample index) that holds it,
 * into a cache of two blocks of frames shared by the matrix's row channels (the chain
 * reads them side by side: one pread, or one inflate, serves every row). A block is
 * ROW_BLOCK_BYTES at most (65536 frames of 8 doubles); two, so that reads straddling a
 * block boundary do not send a compressed stream back to its start. */
enum { ROW_BLOCK_BYTES = 4 << 20 };

/* The buffers and the descriptor of the range reads; 0 when they cannot be had. */
static int v5_io_ready(mat_reader *r)
{
    if ((r->v5buf == NULL && (r->v5buf = malloc(V5_PIECE)) == NULL) ||
        (r->v5out == NULL && (r->v5out = malloc(V5_PIECE)) == NULL))
        return 0;
    return r->fd >= 0 || (r->fd = open(r->path, O_RDONLY | O_CLOEXEC)) >= 0;
}

/* 1 when channel c is read by range, else 0 (read whole, the cache); the answer kept in
 * c->v5. Ranged: a top-level vector, column or row of a real numeric v5 or v4 variable
 * whose data element the walk found, fitting its variable. A row's matrix shares the
 * stream and the block cache of its first row channel (c->lead). */
static int v5_ranged(mat_reader *r, mchan *c)
{
    if (c->v5 != 0)
        return c->v5 > 0;
    c->v5 = -1;
    if (c->fat != 0 && v5_io_ready(r)) {
        c->v5 = 1;          /* struct_fields checked where it is and that it fits */
        return 1;
    }
    if ((r->version != 5 && r->version != 4) || r->el == NULL || c->v != r->top[c->top] ||
        !is_real_numeric(c->v))
        return 0;
    const element *e = &r->el[c->top];
    const size_t es = e->data_type > 0 ? Mat_SizeOf((enum matio_types)e->data_type) : 0;
    const uint64_t n = numel(c->v);
    if (e->corrupt || e->data_at == 0 || es == 0 || es > 8 || e->data_bytes / es < n)
        return 0;
    const uint64_t end = 8 + e->data_at + n * es;   /* from the miMATRIX tag */
    if (e->compressed ? e->inflated == 0 || end > e->inflated : end > e->bytes)
        return 0;
    if (!v5_io_ready(r))
        return 0;
    if (c->rows) {
        const size_t k = c->v->dims[0];
        size_t lead = (size_t)(c - r->ch);
        for (size_t i = 0; i < r->n_ch; i++)
            if (r->ch[i].v == c->v && r->ch[i].rows) {
                lead = i;
                break;
            }
        mchan *l = &r->ch[lead];
        if (l->rblk[0] == NULL) {
            size_t frames = ROW_BLOCK_BYTES / (k * es);
            if (frames == 0)
                frames = 1;
            for (int s = 0; s < 2; s++) {
                if ((l->rblk[s] = malloc(frames * k * es)) == NULL)
                    return 0;
                l->rfirst[s] = SIZE_MAX;
            }
            l->rframes = frames;
        }
        c->lead = lead;
    }
    c->v5 = 1;
    return 1;
}

/* The next piece of c's compressed element e (zbytes after its tag) into the inflate
 * stream's input. */
static int refill_input(mat_reader *r, mchan *c, const element *e, uint64_t zbytes)
{
    size_t k = zbytes - c->zin < V5_PIECE ? (size_t)(zbytes - c->zin) : V5_PIECE;
    ssize_t got = pread(r->fd, c->zbuf, k, (off_t)(e->offset + 8 + c->zin));
    if (got <= 0)
        return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, got < 0 ? strerror(errno)
                                                                             : "it ended early");
    c->z->next_in = c->zbuf;
    c->z->avail_in = (uInt)got;
    c->zin += (uint64_t)got;
    return GB_OK;
}

/* The next `want` bytes of c's inflated variable into dst (NULL: skipped), from
 * c->zpos on. */
static int v5_inflate(mat_reader *r, mchan *c, unsigned char *dst, size_t want)
{
    const element *e = &r->el[c->top];
    z_stream *z = c->z;
    int rc;
    const uint64_t zbytes = e->bytes - 8;
    while (want > 0) {
        if (c->zend)
            return gb_error_set(GB_EDATA, "'%s': compressed variable '%s' ends before its data "
                                "(corrupt)", r->path, c->v->name);
        if (z->avail_in == 0 && c->zin < zbytes && (rc = refill_input(r, c, e, zbytes)) != GB_OK)
            return rc;
        size_t m = want < V5_PIECE ? want : V5_PIECE;
        z->next_out = dst != NULL ? dst : r->v5out;
        z->avail_out = (uInt)m;
        int zr = inflate(z, Z_NO_FLUSH);
        size_t made = m - z->avail_out;
        if (zr == Z_STREAM_END)
            c->zend = 1;
        else if (zr != Z_OK && !(zr == Z_BUF_ERROR && made > 0))
            return gb_error_set(GB_EDATA, "'%s': compressed variable '%s' is corrupt (its deflate "
                                "stream or checksum is bad)", r->path, c->v->name);
        if (made == 0 && z->avail_in == 0 && c->zin >= zbytes && !c->zend)
            return gb_error_set(GB_EDATA, "'%s': compressed variable '%s' is truncated", r->path,
                                c->v->name);
        c->zpos += made;
        want -= made;
        if (dst != NULL)
            dst += made;
    }
    return GB_OK;
}

/* c's compressed stream at plain byte `at` (from the miMATRIX tag): a stream behind it
 * goes on, one past it starts again from the variable's start. */
static int v5_seek(mat_reader *r, mchan *c, uint64_t at)
{
    if (c->z == NULL || c->zpos > at) {
        if (c->z == NULL) {
            if ((c->zbuf == NULL && (c->zbuf = malloc(V5_PIECE)) == NULL) ||
                (c->z = calloc(1, sizeof *c->z)) == NULL || inflateInit(c->z) != Z_OK) {
                free(c->z);
                c->z = NULL;
                return gb_error_set(GB_ENOMEM, "out of memory");
            }
        } else if (inflateReset(c->z) != Z_OK) {
            return gb_error_set(GB_ENOMEM, "out of memory");
        }
        c->z->avail_in = 0;
        c->zpos = c->zin = 0;
        c->zend = 0;
    }
    return v5_inflate(r, c, NULL, (size_t)(at - c->zpos));
}

/* After the last byte of the variable's data: on to the stream's end, for its adler-32
 * (the data element is padded to 8 bytes; anything more after it is not read). */
static int v5_finish(mat_reader *r, mchan *c)
{
    const element *e = &r->el[c->top];
    const int dtype = c->fat ? c->fdtype : e->data_type;
    const size_t es = Mat_SizeOf((enum matio_types)dtype);
    const uint64_t end = (c->fat ? c->fat : 8 + e->data_at) + (uint64_t)numel(c->v) * es;
    const uint64_t zbytes = e->bytes - 8;
    z_stream *z = c->z;
    int rc = GB_OK;
    while (rc == GB_OK && c->zpos >= end && c->zpos - end <= 8 && !c->zend) {
        if (z->avail_in == 0 && c->zin < zbytes && (rc = refill_input(r, c, e, zbytes)) != GB_OK)
            return rc;
        z->next_out = r->v5out;
        z->avail_out = V5_PIECE;
        int zr = inflate(z, Z_NO_FLUSH);
        const size_t made = V5_PIECE - z->avail_out;
        if (zr == Z_STREAM_END)
            c->zend = 1;
        else if (zr != Z_OK || (made == 0 && z->avail_in == 0 && c->zin >= zbytes))
            rc = gb_error_set(GB_EDATA, "'%s': compressed variable '%s' is corrupt or truncated (its "
                              "deflate stream or checksum is bad)", r->path, c->v->name);
        c->zpos += made;
    }
    return rc;
}

/* `n` bytes at plain byte `at` of an uncompressed element e into dst. */
static int plain_read(mat_reader *r, const mchan *c, const element *e, uint64_t at, unsigned char *dst,
                      size_t n)
{
    while (n > 0) {
        ssize_t got = pread(r->fd, dst, n, (off_t)(e->offset + at));
        if (got <= 0)
            return gb_error_set(GB_EIO, "cannot read '%s' (channel '%s'): %s", r->path, c->info.name,
                                got < 0 ? strerror(errno) : "it ended early");
        dst += got;
        n -= (size_t)got;
        at += (uint64_t)got;
    }
    return GB_OK;
}

/* The cache slot of the lead channel l that holds block b of its matrix (frames
 * [b F, b F + F)), loaded if neither does (the one used longer ago is replaced). */
static int row_block(mat_reader *r, mchan *l, size_t b, const unsigned char **out, size_t *frames)
{
    const element *e = &r->el[l->top];
    const size_t es = Mat_SizeOf((enum matio_types)e->data_type);
    const size_t k = l->v->dims[0], n = l->v->dims[1], F = l->rframes;
    const size_t first = b * F, m = n - first < F ? n - first : F;
    *frames = m;
    for (int s = 0; s < 2; s++)
        if (l->rfirst[s] == first) {
            l->rlast = s;
            *out = l->rblk[s];
            return GB_OK;
        }
    const int s = !l->rlast;
    const uint64_t at = 8 + e->data_at + (uint64_t)first * k * es;
    const size_t bytes = m * k * es;
    int rc;
    l->rfirst[s] = SIZE_MAX;
    if (!e->compressed) {
        rc = plain_read(r, l, e, at, l->rblk[s], bytes);
    } else {
        rc = v5_seek(r, l, at);
        if (rc == GB_OK)
            rc = v5_inflate(r, l, l->rblk[s], bytes);
        if (rc == GB_OK && first + m == n)
            rc = v5_finish(r, l);
    }
    if (rc != GB_OK)
        return rc;
    l->rfirst[s] = first;
    l->rlast = s;
    *out = l->rblk[s];
    return GB_OK;
}

/* out[len] = samples [o, o + len) of a v4/v5 channel v5_ranged accepted: the values the
 * whole read gives (the same bytes, raw_to_double). */
static int v5_range(mat_reader *r, mchan *c, size_t o, double *out, size_t len)
{
    const element *e = &r->el[c->top];
    size_t es = Mat_SizeOf((enum matio_types)e->data_type);
    const matvar_t *v = c->v;
    if (c->rows) {
        mchan *l = &r->ch[c->lead];
        const size_t k = v->dims[0], F = l->rframes;
        while (len > 0) {
            const unsigned char *blk;
            size_t frames;
            int rc = row_block(r, l, o / F, &blk, &frames);
            if (rc != GB_OK)
                return rc;
            const size_t j = o % F, m = frames - j < len ? frames - j : len;
            raw_to_double(blk, e->data_type, e->be, j * k + c->col, k, out, m);
            out += m;
            len -= m;
            o += m;
        }
        return GB_OK;
    }
    const uint64_t first = (v->dims[0] == 1 || v->dims[1] == 1) ? o : (uint64_t)c->col * v->dims[0] + o;
    const int dtype = c->fat ? c->fdtype : e->data_type;
    es = Mat_SizeOf((enum matio_types)dtype);
    uint64_t at = (c->fat ? c->fat : 8 + e->data_at) + first * es;      /* from the miMATRIX tag */
    const size_t per = V5_PIECE / es;
    if (!e->compressed) {
        while (len > 0) {
            size_t m = len < per ? len : per;
            int rc = plain_read(r, c, e, at, r->v5buf, m * es);
            if (rc != GB_OK)
                return rc;
            raw_to_double(r->v5buf, dtype, e->be, 0, 1, out, m);
            out += m;
            len -= m;
            at += m * es;
        }
        return GB_OK;
    }
    int rc = v5_seek(r, c, at);
    while (rc == GB_OK && len > 0) {
        size_t m = len < per ? len : per;
        rc = v5_inflate(r, c, r->v5out, m * es);
        if (rc == GB_OK)
            raw_to_double(r->v5out, dtype, e->be, 0, 1, out, m);
        out += m;
        len -= m;
    }
    /* the last sample of the variable: on to the stream's end, for its checksum */
    if (rc == GB_OK)
        rc = v5_finish(r, c);
    return rc;
}

/* ---- v5 struct fields by range ---- */

/* A field of a 1x1 v5 struct as struct_fields found it: its class, its real data's MAT
 * type, plain byte (from the struct's miMATRIX tag) and size; a small one's bytes. */
typedef struct sfield {
    char name[64];
    int cls, dtype;
    uint64_t at, nbytes;
    unsigned char *small;   /* [nbytes] when nbytes <= SMALL_FIELD, else NULL */
} sfield;

enum { SMALL_FIELD = 4096, FIELD_NAMES_MAX = 1 << 16 };

static void sfields_free(sfield *f, size_t n)
{
    for (size_t k = 0; f != NULL && k < n; k++)
        free(f[k].small);
    free(f);
}

/* `n` bytes at plain byte `at` of c's top variable (uncompressed: pread; compressed:
 * c's stream, forward) into dst. */
static int var_bytes(mat_reader *r, mchan *c, uint64_t at, unsigned char *dst, size_t n)
{
    const element *e = &r->el[c->top];
    if (at + n > (e->compressed ? e->inflated : e->bytes))
        return gb_error_set(GB_EDATA, "'%s': struct '%s': a field runs past the variable (corrupt)", r->path,
                            r->top[c->top]->name);
    if (!e->compressed)
        return plain_read(r, c, e, at, dst, n);
    int rc = v5_seek(r, c, at);
    return rc == GB_OK ? v5_inflate(r, c, dst, n) : rc;
}

/* The sub-element tag at p (8 bytes): type, byte count, where its data starts (from p)
 * and the step to the next tag (MathWorks, "MAT-File Format": the small data element
 * format packs type and count into 4 bytes, the data into the next 4). 0 malformed. */
static int sub_tag(const unsigned char *p, int be, uint32_t *t, uint32_t *nb, uint32_t *at, uint64_t *step)
{
    uint32_t x = get_u32(p, be);
    if (x >> 16) {
        *t = x & 0xffff;
        *nb = x >> 16;
        *at = 4;
        *step = 8;
        return *nb <= 4;
    }
    *t = x;
    *nb = get_u32(p + 4, be);
    *at = 8;
    *step = 8 + (((uint64_t)*nb + 7) & ~(uint64_t)7);
    return 1;
}

/* The fields of c's top variable, a 1x1 struct in a v5 file, walked in one forward pass
 * over its element (array flags, dimensions, name, field name length, field names, then
 * one miMATRIX a field, each with its flags, dimensions, empty name and real data): 1
 * found (*out[*n]), 0 a layout not walked here (the caller reads the struct whole), -1
 * a read failed (error set). */
static int struct_fields(mat_reader *r, mchan *c, sfield **out, size_t *n_out)
{
    *out = NULL;
    *n_out = 0;
    const element *e = &r->el[c->top];
    const int be = e->be;
    const uint64_t total = e->compressed ? e->inflated : e->bytes;
    if (r->version != 5 || e->corrupt || e->cls != MAT_C_STRUCT || total < 8 || !v5_io_ready(r))
        return 0;
    unsigned char h[512];
    size_t hn = total < sizeof h ? (size_t)total : sizeof h;
    if (var_bytes(r, c, 0, h, hn) != GB_OK)
        return -1;
    uint64_t pos = 8;       /* after the miMATRIX tag */
    uint32_t t, nb, at, field_len = 0;
    uint64_t step;
    for (int sub = 0; sub < 4; sub++) {
        if (pos + 8 > hn || !sub_tag(h + pos, be, &t, &nb, &at, &step) || pos + at + nb > hn)
            return 0;
        if (sub == 3) {
            if (t != MAT_T_INT32 || nb != 4)
                return 0;
            field_len = get_u32(h + pos + at, be);
        }
        pos += step;
    }
    if (pos + 8 > hn || !sub_tag(h + pos, be, &t, &nb, &at, &step) || t != MAT_T_INT8 || field_len == 0 ||
        field_len > 64 || nb > FIELD_NAMES_MAX || nb % field_len != 0)
        return 0;
    const size_t nf = nb / field_len;
    unsigned char *names = malloc(nb ? nb : 1);
    sfield *f = calloc(nf ? nf : 1, sizeof *f);
    int rc = names != NULL && f != NULL ? 1 : 0;
    if (rc == 1 && var_bytes(r, c, pos + at, names, nb) != GB_OK)
        rc = -1;
    pos += step;
    for (size_t k = 0; rc == 1 && k < nf; k++) {
        memcpy(f[k].name, names + k * field_len, field_len);
        f[k].name[field_len < sizeof f[k].name ? field_len : sizeof f[k].name - 1] = '\0';
        unsigned char tag[8], b[256];
        if (pos + 8 > total || var_bytes(r, c, pos, tag, 8) != GB_OK) {
            rc = pos + 8 > total ? 0 : -1;
            break;
        }
        const uint32_t ft = get_u32(tag, be), fnb = get_u32(tag + 4, be);
        const uint64_t payload = pos + 8, next = payload + (((uint64_t)fnb + 7) & ~(uint64_t)7);
        if (ft != MAT_T_MATRIX || payload + fnb > total) {
            rc = 0;
            break;
        }
        const size_t bn = fnb < sizeof b ? fnb : sizeof b;
        if (bn > 0 && var_bytes(r, c, payload, b, bn) != GB_OK) {
            rc = -1;
            break;
        }
        uint64_t q = 0;
        for (int sub = 0; bn > 0 && sub < 4; sub++) {
            if (q + 8 > bn || !sub_tag(b + q, be, &t, &nb, &at, &step))
                break;
            if (sub == 0 && t == MAT_T_UINT32 && nb == 8 && q + at + 8 <= bn)
                f[k].cls = (int)(get_u32(b + q + at, be) & 0xff) | (get_u32(b + q + at, be) & 0x800 ? 0x100 : 0);
            if (sub == 3 && payload + q + at + nb <= next) {
                f[k].dtype = (int)t;
                f[k].at = payload + q + at;
                f[k].nbytes = nb;
            }
            q += step;
        }
        if (f[k].at != 0 && f[k].nbytes <= SMALL_FIELD) {
            if ((f[k].small = malloc(f[k].nbytes ? f[k].nbytes : 1)) == NULL) {
                rc = 0;
                break;
            }
            if (var_bytes(r, c, f[k].at, f[k].small, (size_t)f[k].nbytes) != GB_OK) {
                rc = -1;
                break;
            }
        }
        pos = next;
    }
    free(names);
    if (rc != 1) {
        sfields_free(f, nf);
        return rc;
    }
    *out = f;
    *n_out = nf;
    return 1;
}

static const sfield *sfield_named(const sfield *f, size_t n, const char *name)
{
    for (size_t k = 0; k < n; k++)
        if (strcmp(f[k].name, name) == 0)
            return &f[k];
    return NULL;
}

/* A real numeric scalar field's value (struct_fields kept its bytes): 1, else 0. */
static int sfield_scalar(const sfield *f, int be, double *x)
{
    const size_t es = f != NULL && f->dtype > 0 ? Mat_SizeOf((enum matio_types)f->dtype) : 0;
    if (f == NULL || f->small == NULL || (f->cls & 0x100) || !is_numeric_class((enum matio_classes)(f->cls & 0xff)) ||
        es == 0 || f->nbytes != es)
        return 0;
    return raw_to_double(f->small, f->dtype, be, 0, 1, x, 1);
}

/* A char field's text as char_value makes it (blanks for NUL, code units above 0x7f
 * of wide characters '?', trailing blanks dropped): a malloc'd string, or NULL. */
static char *sfield_text(const sfield *f, int be)
{
    if (f == NULL || f->small == NULL || (f->cls & 0xff) != MAT_C_CHAR)
        return NULL;
    const size_t es = f->dtype == MAT_T_UINT16 || f->dtype == MAT_T_UTF16 || f->dtype == MAT_T_INT16 ? 2
                    : f->dtype == MAT_T_UINT32 || f->dtype == MAT_T_UTF32 || f->dtype == MAT_T_INT32 ? 4 : 1;
    size_t n = (size_t)f->nbytes / es;
    char *s = malloc(n + 1);
    if (s == NULL)
        return NULL;
    for (size_t k = 0; k < n; k++) {
        unsigned ch = es == 1 ? f->small[k] : get_u32(f->small + k * es, be);
        if (es == 2)
            ch = be ? (unsigned)f->small[2 * k] << 8 | f->small[2 * k + 1]
                    : (unsigned)f->small[2 * k + 1] << 8 | f->small[2 * k];
        s[k] = ch == 0 ? ' ' : ch < 0x80 || es == 1 ? (char)ch : '?';
    }
    s[n] = '\0';
    while (n > 0 && s[n - 1] == ' ')
        s[--n] = '\0';
    return s;
}

static void mat_close(gb_io_reader *base)
{
    reader_free((mat_reader *)base);
}

static int mat_read(gb_io_reader *base, size_t i, size_t o, double *out, size_t len)
{
    mat_reader *r = (mat_reader *)base;
    mchan *c = &r->ch[i];
    int rc = GB_OK;
    if (c->fixed != NULL) {
        memcpy(out, c->fixed + o, len * sizeof *out);
        return GB_OK;
    }
    lock(r);
    if (c->stream) {
        rc = stream_range(r, c, o, out, len);
    } else if (c->cache == NULL && v5_ranged(r, c)) {
        rc = v5_range(r, c, o, out, len);
    } else {
        if (c->cache == NULL)
            rc = fill_caches(r, c);
        if (rc == GB_OK)
            memcpy(out, c->cache + o, len * sizeof *out);
    }
    unlock(r);
    return rc;
}

/* A direct v7.3 channel whole into out[length]: every chunk's stored size first, one
 * buffer for them all (big pages: the page faults of a growing buffer cost more than
 * the inflating), then each chunk read and inflated straight into out where it lands
 * whole. 1 done, 0 not possible this way (the chunked reader takes over), -1 failed
 * (error set). r locked by the caller. */
static int direct_load(mat_reader *r, mchan *c, double *out)
{
#if H5_VERSION_GE(1, 10, 3)
    const size_t n = c->info.length, C = c->chunk, nk = (n + C - 1) / C, plain_bytes = C * c->elem;
    if (nk < 4)
        return 0;
    hsize_t *stored = malloc(nk * sizeof *stored);
    if (stored == NULL)
        return 0;
    size_t most = 0;
    int rc = 1;
    for (size_t k = 0; rc == 1 && k < nk; k++) {
        hsize_t off[2] = { 0, 0 };
        off[c->long_dim] = (hsize_t)(k * C);
        if (H5Dget_chunk_storage_size(c->dset, off, &stored[k]) < 0) {
            H5Eclear2(H5E_DEFAULT);
            rc = 0;
        } else if (stored[k] == 0 || stored[k] > (hsize_t)r->file_size ||
                   stored[k] > (hsize_t)plain_bytes + plain_bytes / 8 + 1024) {
            rc = -1;
            gb_error_set(GB_EDATA, "'%s': channel '%s': chunk %zu (samples %zu to %zu) is corrupt", r->path,
                         c->info.name, k, k * C, (k + 1) * C);
        } else if ((size_t)stored[k] > most) {
            most = (size_t)stored[k];
        }
    }
    unsigned char *raw = rc == 1 ? gb_big_alloc(most) : NULL, *tmp = NULL;
    if (rc == 1 && raw == NULL)
        rc = 0;
    for (size_t k = 0; rc == 1 && k < nk; k++) {
        hsize_t off[2] = { 0, 0 };
        off[c->long_dim] = (hsize_t)(k * C);
        uint32_t mask = 0;
        if (H5Dread_chunk(c->dset, H5P_DEFAULT, off, &mask, raw) < 0) {
            H5Eclear2(H5E_DEFAULT);
            rc = 0;
            break;
        }
        const size_t first = k * C, m = n - first < C ? n - first : C;
        unsigned char *dst = c->elem == 8 && m == C ? (unsigned char *)(out + first) : NULL;
        if (dst == NULL && tmp == NULL && (tmp = malloc(plain_bytes)) == NULL) {
            rc = 0;
            break;
        }
        if (dst == NULL)
            dst = tmp;
        int ok;
        if (c->deflated && !(mask & 1u)) {
            size_t got = 0;
            ok = libdeflate_zlib_decompress(r->inflater, raw, (size_t)stored[k], dst, plain_bytes, &got) ==
                     LIBDEFLATE_SUCCESS && got == plain_bytes;
        } else {
            ok = stored[k] == plain_bytes;
            if (ok)
                memcpy(dst, raw, plain_bytes);
        }
        if (!ok) {
            rc = -1;
            gb_error_set(GB_EDATA, "'%s': channel '%s': chunk %zu (samples %zu to %zu) is corrupt", r->path,
                         c->info.name, k, first, first + C);
        } else if (dst == tmp) {
            if (c->elem == 8) {
                memcpy(out + first, tmp, m * 8);
            } else {
                for (size_t j = 0; j < m; j++) {
                    float f;
                    memcpy(&f, tmp + 4 * j, 4);
                    out[first + j] = (double)f;
                }
            }
        }
    }
    free(tmp);
    free(raw);
    free(stored);
    return rc;
#else
    (void)r; (void)c; (void)out;
    return 0;
#endif
}

static int mat_load(gb_io_reader *base, size_t i, double **data)
{
    mat_reader *r = (mat_reader *)base;
    mchan *c = &r->ch[i];
    *data = NULL;
    if (c->info.length == 0)
        return GB_OK;
    int rc = GB_OK;
    if (c->fixed != NULL) {
        if ((*data = gb_big_alloc(c->info.length * sizeof **data)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory for channel '%s'", c->info.name);
        memcpy(*data, c->fixed, c->info.length * sizeof **data);
        return GB_OK;
    }
    if (c->stream) {
        double *x = gb_big_alloc(c->info.length * sizeof *x);
        if (x == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)", c->info.name,
                                c->info.length);
        lock(r);
        if (c->direct == 0)
            direct_open(r, c);
        int fast = c->direct == 1 ? direct_load(r, c, x) : 0;
        rc = fast > 0 ? GB_OK : fast < 0 ? gb_error_code() : stream_range(r, c, 0, x, c->info.length);
        unlock(r);
        if (rc != GB_OK) {
            free(x);
            return rc;
        }
        *data = x;
        return GB_OK;
    }
    lock(r);
    if (c->cache == NULL)
        rc = fill_caches(r, c);
    unlock(r);
    if (rc != GB_OK)
        return rc;
    *data = c->cache;   /* handed over: read again, it is inflated again */
    c->cache = NULL;
    return GB_OK;
}

static int mat_meta(gb_io_reader *base, gb_recording *rec)
{
    mat_reader *r = (mat_reader *)base;
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < r->n_meta; i++)
        rc = r->meta_is_num[i] ? gb_recording_set_meta_number(rec, r->meta_keys[i], r->meta_nums[i])
                               : gb_recording_set_meta_string(rec, r->meta_keys[i], r->meta_strs[i]);
    return rc;
}

/* Every chunk of a direct channel handed over by HDF5 as stored (index entry, then
 * H5Dread_chunk: no filter, no conversion): 1, or 0 when HDF5 refused one (the
 * process would then read that chunk through libmatio). A chunk the direct path
 * refuses by its size alone is not read: the process refuses it the same way. r locked. */
static int direct_chunks_readable(mat_reader *r, mchan *c)
{
#if H5_VERSION_GE(1, 10, 3)
    const size_t nk = (c->info.length + c->chunk - 1) / c->chunk;
    for (size_t k = 0; k < nk; k++) {
        hsize_t stored;
        uint32_t mask;
        if (fetch_chunk(r, c, k, &stored, &mask) == 0)
            return 0;
    }
    return 1;
#else
    (void)r; (void)c;
    return 0;
#endif
}

/* In the isolated child (src/io/isolate.c), for a v7.3 file: what the process's reads
 * will ask of HDF5, asked first, so that a corrupt dataset that crashes HDF5 inside
 * H5Dread (the fuzzers found one: H5D__contig_read, a memcpy from NULL) crashes the
 * child, not the process. A direct channel: every chunk's index entry and stored
 * bytes (its decoding is libdeflate's, in the process); any other channel (libmatio,
 * i.e. H5Dread), and a direct one whose chunk HDF5 would not hand over, read whole
 * here, block by block. v4 and v5 files are parsed by our own code: nothing to do.
 * The cost: a libmatio channel of a v7.3 file is read twice (docs/io.md). */
static int mat_check(gb_io_reader *base)
{
    mat_reader *r = (mat_reader *)base;
    if (r->version != 73)
        return GB_OK;
    enum { BLOCK = 65536 };
    double *buf = NULL;
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < r->n_ch; i++) {
        mchan *c = &r->ch[i];
        if (c->info.length == 0)
            continue;
        int whole = 1;
        if (c->stream) {
            lock(r);
            if (c->direct == 0)
                direct_open(r, c);
            if (c->direct == 1)
                whole = !direct_chunks_readable(r, c);
            unlock(r);
        }
        if (!whole)
            continue;
        if (buf == NULL && (buf = malloc(BLOCK * sizeof *buf)) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            break;
        }
        for (size_t o = 0; rc == GB_OK && o < c->info.length; o += BLOCK)
            rc = mat_read(base, i, o, buf, c->info.length - o < BLOCK ? c->info.length - o : BLOCK);
    }
    free(buf);
    return rc;
}

static const gb_io_reader_ops mat_ops = {
    .close = mat_close, .read = mat_read, .load = mat_load, .meta = mat_meta, .check = mat_check
};

/* ---- open: finding the channels ---- */

typedef struct found {
    mchan *ch;
    size_t n, cap;
    char skipped[256];   /* what was not taken, for the "no channel" message */
    size_t objects;      /* MATLAB objects among them (table, timetable, ...) */
    size_t used;
} found;

static void note_skipped(found *f, const char *name, const char *why)
{
    if (f->used + 8 >= sizeof f->skipped)
        return;
    int w = snprintf(f->skipped + f->used, sizeof f->skipped - f->used, "%s%s (%s)", f->used ? ", " : "",
                     name, why);
    if (w > 0)
        f->used = f->used + (size_t)w < sizeof f->skipped ? f->used + (size_t)w : sizeof f->skipped - 1;
}

static mchan *add_chan(found *f, const char *name, matvar_t *v, size_t top)
{
    if (f->n == f->cap) {
        size_t nc = f->cap ? 2 * f->cap : 16;
        mchan *g = realloc(f->ch, nc * sizeof *g);
        if (g == NULL) {
            gb_error_set(GB_ENOMEM, "out of memory");
            return NULL;
        }
        f->ch = g;
        f->cap = nc;
    }
    mchan *c = &f->ch[f->n];
    memset(c, 0, sizeof *c);
    c->name = strdup(name);
    if (c->name == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    f->n++;
    c->v = v;
    c->top = top;
    c->info.name = c->name;
    c->info.length = numel(v);
    return c;
}

/* Does the variable's data fit what the file holds for it (v4/v5)? */
static int check_fits(const mat_reader *r, size_t i, const matvar_t *v)
{
    if (r->el == NULL && r->version != 73)
        return GB_OK;
    const element *e = r->el != NULL ? &r->el[i] : NULL;
    const size_t n = numel(v);
    if (n == SIZE_MAX)
        return gb_error_set(GB_EDATA, "'%s': variable '%s' claims more elements than can exist", r->path,
                            v->name);
    if (r->version == 4) {
        /* the walk computed its size from the header */
        return GB_OK;
    }
    if (r->version == 73) {
        /* a byte an element at least, deflate at most 1100:1 */
        if ((uint64_t)n / MAX_INFLATE_RATIO > (uint64_t)r->file_size)
            return gb_error_set(GB_EDATA, "'%s': variable '%s' claims %zu elements, more than the file could "
                                "hold (corrupt)", r->path, v->name, n);
        return GB_OK;
    }
    if (e->compressed) {
        if ((uint64_t)n > e->bytes * MAX_INFLATE_RATIO)
            return gb_error_set(GB_EDATA, "'%s': compressed variable '%s' claims %zu elements in %llu "
                                "bytes (corrupt)", r->path, v->name, n, (unsigned long long)e->bytes);
        return GB_OK;
    }
    if (is_real_numeric(v) && n > 0) {
        size_t es = e->data_type > 0 ? Mat_SizeOf((enum matio_types)e->data_type) : 0;
        if (es == 0 || (uint64_t)n > e->data_bytes / es)
            return gb_error_set(GB_EDATA, "'%s' is truncated or corrupt: variable '%s' claims %zu "
                                "elements, its data holds %llu bytes", r->path, v->name, n,
                                (unsigned long long)e->data_bytes);
    }
    return GB_OK;
}

/* Field `name` of a 1x1 struct, or NULL. Not Mat_VarGetStructFieldByName: a corrupt
 * struct can come out of libmatio with missing field names or no field table, which
 * that function dereferences (found by fuzz/fuzz_mat.c). */
static matvar_t *field_of(matvar_t *s, const char *name)
{
    if (s == NULL || s->class_type != MAT_C_STRUCT || s->data == NULL)
        return NULL;
    const unsigned nf = Mat_VarGetNumberOfFields(s);
    char *const *names = Mat_VarGetStructFieldnames(s);
    if (nf == 0 || names == NULL || s->nbytes < nf * sizeof(matvar_t *))
        return NULL;
    for (unsigned k = 0; k < nf; k++)
        if (names[k] != NULL && strcmp(names[k], name) == 0)
            return ((matvar_t **)s->data)[k];
    return NULL;
}

/* take_struct's v5 reading: c's data field located (c->fat) and its rate, unit and ppr
 * fields read by struct_fields, as the libmatio path below reads them; c->fat stays 0
 * (the struct is read whole) when the layout is not the one walked here. */
static int take_struct_v5(mat_reader *r, mchan *c, matvar_t *s, const matvar_t *data)
{
    sfield *sf = NULL;
    size_t nsf = 0;
    const int got = struct_fields(r, c, &sf, &nsf);
    if (got < 0)
        return gb_error_code();
    const int be = r->el[c->top].be;
    const sfield *d = NULL;
    for (size_t k = 0; got > 0 && d == NULL && DATA_FIELDS[k] != NULL; k++)
        if (field_of(s, DATA_FIELDS[k]) == data)
            d = sfield_named(sf, nsf, DATA_FIELDS[k]);
    const size_t es = d != NULL && d->dtype > 0 ? Mat_SizeOf((enum matio_types)d->dtype) : 0;
    int ok = d != NULL && es > 0 && es <= 8 && !(d->cls & 0x100) &&
             is_numeric_class((enum matio_classes)(d->cls & 0xff)) && d->nbytes / es >= c->info.length;
    int rc = GB_OK;
    double v = 0.0;
    for (size_t k = 0; ok && rc == GB_OK && c->info.sample_rate == 0.0 && RATE_NAMES[k] != NULL; k++)
        if (is_scalar(field_of(s, RATE_NAMES[k])))
            ok = sfield_scalar(sfield_named(sf, nsf, RATE_NAMES[k]), be, &v) &&
                 (rc = check_rate(r, RATE_NAMES[k], v, 0, &c->info.sample_rate)) == GB_OK;
    for (size_t k = 0; ok && rc == GB_OK && c->info.sample_rate == 0.0 && DT_NAMES[k] != NULL; k++)
        if (is_scalar(field_of(s, DT_NAMES[k])))
            ok = sfield_scalar(sfield_named(sf, nsf, DT_NAMES[k]), be, &v) &&
                 (rc = check_rate(r, DT_NAMES[k], v, 1, &c->info.sample_rate)) == GB_OK;
    for (size_t k = 0; ok && rc == GB_OK && UNIT_NAMES[k] != NULL && c->unit == NULL; k++)
        if (is_char_row(field_of(s, UNIT_NAMES[k])))
            ok = (c->unit = sfield_text(sfield_named(sf, nsf, UNIT_NAMES[k]), be)) != NULL;
    for (size_t k = 0; ok && rc == GB_OK && PPR_NAMES[k] != NULL; k++)
        if (is_scalar(field_of(s, PPR_NAMES[k])))
            ok = sfield_scalar(sfield_named(sf, nsf, PPR_NAMES[k]), be, &v) &&
                 (rc = check_ppr(r, PPR_NAMES[k], v, &c->info.ppr)) == GB_OK;
    if (rc == GB_OK && ok) {
        c->fat = d->at;
        c->fdtype = d->dtype;
    } else if (rc == GB_OK) {
        /* not this layout: the libmatio path from the start */
        c->info.sample_rate = 0.0;
        c->info.ppr = 0;
        free(c->unit);
        c->unit = NULL;
    }
    sfields_free(sf, nsf);
    return rc;
}

/* A 1x1 struct with a data field: one channel named after the struct. */
static int take_struct(mat_reader *r, found *f, size_t i, const gb_read_options *opt)
{
    matvar_t *s = r->top[i];
    const char *name = s->name;
    matvar_t *data = NULL;
    for (size_t k = 0; data == NULL && DATA_FIELDS[k] != NULL; k++)
        data = field_of(s, DATA_FIELDS[k]);
    if (data == NULL || !is_vector(data)) {
        note_skipped(f, name, data == NULL ? "struct without a data field" : "struct data not a real vector");
        return GB_OK;
    }
    if (!gb_io_selected(opt, name)) {
        mchan *c = add_chan(f, name, data, i);   /* listed for the selection check, dropped later */
        if (c == NULL)
            return GB_ENOMEM;
        c->info.sample_rate = -1.0;
        return GB_OK;
    }
    int rc = r->version == 73 ? check_fits(r, i, data) : GB_OK;
    if (rc != GB_OK)
        return rc;
    mchan *c = add_chan(f, name, data, i);
    if (c == NULL)
        return GB_ENOMEM;
    c->info.length = numel(data);
    /* v5: the fields located in one pass over the struct's element, the small ones
     * read, the data field read by range later (v5_range) */
    if (r->version == 5 && r->el != NULL) {
        rc = take_struct_v5(r, c, s, data);
        if (rc != GB_OK || c->fat != 0)
            return rc;
    }
    if ((rc = read_top(r, i)) != GB_OK)
        return rc;
    /* rate */
    for (size_t k = 0; rc == GB_OK && c->info.sample_rate == 0.0 && RATE_NAMES[k] != NULL; k++) {
        matvar_t *x = field_of(s, RATE_NAMES[k]);
        double v = 0.0;
        if (is_scalar(x) && (rc = scalar_value(r, x, RATE_NAMES[k], &v)) == GB_OK)
            rc = check_rate(r, RATE_NAMES[k], v, 0, &c->info.sample_rate);
    }
    for (size_t k = 0; rc == GB_OK && c->info.sample_rate == 0.0 && DT_NAMES[k] != NULL; k++) {
        matvar_t *x = field_of(s, DT_NAMES[k]);
        double v = 0.0;
        if (is_scalar(x) && (rc = scalar_value(r, x, DT_NAMES[k], &v)) == GB_OK)
            rc = check_rate(r, DT_NAMES[k], v, 1, &c->info.sample_rate);
    }
    for (size_t k = 0; rc == GB_OK && UNIT_NAMES[k] != NULL && c->unit == NULL; k++) {
        matvar_t *x = field_of(s, UNIT_NAMES[k]);
        if (is_char_row(x))
            rc = char_value(r, x, UNIT_NAMES[k], &c->unit);
    }
    for (size_t k = 0; rc == GB_OK && PPR_NAMES[k] != NULL; k++) {
        matvar_t *x = field_of(s, PPR_NAMES[k]);
        double v = 0.0;
        if (is_scalar(x) && (rc = scalar_value(r, x, PPR_NAMES[k], &v)) == GB_OK)
            rc = check_ppr(r, PPR_NAMES[k], v, &c->info.ppr);
    }
    /* a struct field is inflated with its struct (v5) or read by libmatio as it
     * likes (v7.3): held whole */
    c->stream = 0;
    return rc;
}

/* The uniform spacing of a time vector as a rate, or GB_EDATA; r locked. */
static int time_rate(mat_reader *r, size_t i, double *rate)
{
    matvar_t *v = r->top[i];
    const size_t n = numel(v);
    int rc = read_all(r, v, v->name);
    if (rc != GB_OK)
        return rc;
    double *t = malloc(n * sizeof *t);
    if (t == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    to_double(v->data, v->class_type, 0, 1, t, n);
    free(v->data);
    v->data = NULL;
    r->consumed[i] = 1;
    const double dt = (t[n - 1] - t[0]) / (double)(n - 1);
    rc = check_rate(r, v->name, dt, 1, rate);
    for (size_t k = 0; rc == GB_OK && k < n; k++)
        if (!(fabs(t[k] - (t[0] + (double)k * dt)) <= 0.01 * dt))
            rc = gb_error_set(GB_EDATA, "'%s': time vector '%s' is not uniformly spaced (sample %zu is %g "
                              "off a %g s grid): give the rate with --rate HZ", r->path, v->name, k,
                              t[k] - (t[0] + (double)k * dt), dt);
    free(t);
    return rc;
}

/* The channel order a file lists in a char matrix `channels` (one name a row, blank
 * padded), or 0 names. */
static int listed_names(mat_reader *r, char ***names, size_t *n_names)
{
    *names = NULL;
    *n_names = 0;
    matvar_t *v = find_top(r, "channels", NULL);
    if (v == NULL || v->class_type != MAT_C_CHAR || v->rank != 2 || numel(v) == 0)
        return GB_OK;
    int rc = read_all(r, v, "channels");
    if (rc != GB_OK)
        return rc;
    const size_t rows = v->dims[0], cols = v->dims[1], n = numel(v);
    const size_t es = n ? v->nbytes / n : 1;
    char **list = calloc(rows, sizeof *list);
    if (list == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < rows; i++) {
        char *s = malloc(cols + 1);
        if (s == NULL) {
            for (size_t k = 0; k < i; k++)
                free(list[k]);
            free(list);
            return gb_error_set(GB_ENOMEM, "out of memory");
        }
        for (size_t j = 0; j < cols; j++) {
            size_t k = i + j * rows;   /* column-major */
            unsigned c = es == 2 ? ((const uint16_t *)v->data)[k] : ((const unsigned char *)v->data)[k];
            s[j] = c == 0 ? ' ' : c < 0x80 ? (char)c : '?';
        }
        size_t len = cols;
        while (len > 0 && s[len - 1] == ' ')
            len--;
        s[len] = '\0';
        list[i] = s;
    }
    *names = list;
    *n_names = rows;
    return GB_OK;
}

/* The variables of the timetables in a v5 file's subsystem (mat_subsystem.h): one
 * channel each, named as in the table, its unit from the table's units, its rate from
 * the table's row times (uniform within 1 %), else --rate; r locked. */
static int take_timetables(mat_reader *r, const gb_read_options *opt, found *f)
{
    if (r->version != 5 || r->subsys_offset == 0 || r->el == NULL)
        return GB_OK;
    size_t at = SIZE_MAX;
    for (size_t i = 0; i < r->n_top && i < r->n_el; i++)
        if (r->el[i].offset == r->subsys_offset)
            at = i;
    if (at == SIZE_MAX)
        return GB_OK;
    matvar_t *v = r->top[at];
    if (v->class_type != MAT_C_UINT8 && v->class_type != MAT_C_INT8)
        return GB_OK;
    int rc = check_fits(r, at, v);
    if (rc == GB_OK)
        rc = read_all(r, v, "(the subsystem)");
    if (rc != GB_OK)
        return rc;
    const size_t max_inflated = (size_t)(r->file_size > 0 ? r->file_size : 1) * MAX_INFLATE_RATIO;
    rc = gb_mat_timetables(v->data, numel(v), max_inflated, &r->tt, &r->n_tt);
    if (rc != GB_OK) {
        gb_error_prefix("'%s': its MATLAB objects cannot be decoded: ", r->path);
        return rc;
    }
    char note[200] = "";
    for (size_t k = 0; rc == GB_OK && k < r->n_tt; k++) {
        const gb_mat_table *tb = &r->tt[k];
        double fs = 0.0;
        if (tb->step_s > 0.0 && (rc = check_rate(r, "the timetable's row times", tb->step_s, 1, &fs)) == GB_OK) {
            /* a step in ms rounded to its bits: a rate within 1e-9 of a whole number of
             * Hz is that number */
            const double whole = nearbyint(fs);
            if (whole > 0.0 && fabs(fs - whole) <= 1e-9 * fs)
                fs = whole;
        }
        for (size_t j = 0; rc == GB_OK && j < tb->n_vars; j++) {
            mchan *c = add_chan(f, tb->names[j], v, at);
            if (c == NULL)
                return GB_ENOMEM;
            c->fixed = tb->data[j];
            c->info.length = tb->rows;
            c->stream = 0;
            if ((c->unit = strdup(tb->units[j])) == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
            c->info.unit = c->unit;
            if (fs > 0.0)
                c->info.sample_rate = fs;
            else if (gb_io_selected(opt, c->name))
                rc = gb_io_rate_required(opt, r->path, c->name, &c->info.sample_rate);
        }
        if (k == 0)
            snprintf(note, sizeof note, "a MATLAB timetable of %zu variables x %zu rows%s%.10g s", tb->n_vars,
                     tb->rows, tb->step_s > 0.0 ? ", row times every " : " (row times not uniform: --rate)",
                     tb->step_s > 0.0 ? tb->step_s : 0.0);
    }
    if (rc == GB_OK && r->n_tt > 0) {
        f->objects--;
        rc = add_meta(r, "channels_from", 0, 0.0, note);
    }
    return rc;
}

/* The rate of a header struct: a top-level 1x1 struct without a data field (so not a
 * channel) with a scalar field named as a rate (Hz) or an interval (s). It is used only
 * when it is the only such struct and its fields agree (within 1e-4: an interval is
 * often stored rounded); from[] then says which fields gave it. Two candidates:
 * *n_cand = 2 and their names in from[] (the caller refuses where a rate is needed).
 * r locked. */
static int header_struct_rate(mat_reader *r, const unsigned char *used, double *rate, char *from,
                              size_t from_size, int *n_cand)
{
    *rate = 0.0;
    *n_cand = 0;
    from[0] = '\0';
    const char *const *lists[4] = { RATE_NAMES, HEADER_RATE_NAMES, DT_NAMES, HEADER_DT_NAMES };
    size_t cand = 0;
    for (size_t i = 0; i < r->n_top; i++) {
        matvar_t *s = r->top[i];
        if (used[i] || s->name == NULL || s->name[0] == '\0' || s->class_type != MAT_C_STRUCT ||
            s->rank != 2 || numel(s) != 1)
            continue;
        int has_data = 0, has_rate = 0;
        for (size_t k = 0; DATA_FIELDS[k] != NULL && !has_data; k++)
            has_data = field_of(s, DATA_FIELDS[k]) != NULL;
        for (int l = 0; l < 4 && !has_rate; l++)
            for (size_t k = 0; lists[l][k] != NULL && !has_rate; k++)
                has_rate = is_scalar(field_of(s, lists[l][k]));
        if (has_data || !has_rate)
            continue;
        if (*n_cand == 1) {
            char first[200];
            snprintf(first, sizeof first, "%s", r->top[cand]->name);
            snprintf(from, from_size, "'%s' and '%s'", first, s->name);
            *n_cand = 2;
            *rate = 0.0;
            return GB_OK;
        }
        *n_cand = 1;
        cand = i;
    }
    if (*n_cand == 0)
        return GB_OK;
    matvar_t *s = r->top[cand];
    int rc = read_top(r, cand);
    double fs = 0.0;
    const char *fs_field = NULL;
    size_t used_chars = 0;
    for (int l = 0; rc == GB_OK && l < 4; l++) {
        const int is_dt = l >= 2;
        for (size_t k = 0; rc == GB_OK && lists[l][k] != NULL; k++) {
            matvar_t *x = field_of(s, lists[l][k]);
            double v = 0.0, f = 0.0;
            if (!is_scalar(x))
                continue;
            char what[300];
            snprintf(what, sizeof what, "%s.%s", s->name, lists[l][k]);
            if ((rc = scalar_value(r, x, what, &v)) != GB_OK || (rc = check_rate(r, what, v, is_dt, &f)) != GB_OK)
                break;
            if (fs_field == NULL) {
                fs = f;
                fs_field = lists[l][k];
            } else if (fabs(f - fs) > 1e-4 * fs) {
                rc = gb_error_set(GB_EDATA, "'%s': the header struct '%s' gives two rates: %s = %.10g Hz, "
                                  "%s gives %.10g Hz; give the rate with --rate HZ", r->path, s->name,
                                  fs_field, fs, lists[l][k], f);
                break;
            }
            int w = snprintf(from + used_chars, from_size - used_chars, "%s%s.%s = %.10g%s",
                             used_chars ? ", " : "", s->name, lists[l][k], v, is_dt ? " s" : " Hz");
            if (w > 0 && used_chars + (size_t)w < from_size)
                used_chars += (size_t)w;
        }
    }
    if (rc == GB_OK)
        *rate = fs;
    return rc;
}

static int find_channels(mat_reader *r, const gb_read_options *opt, found *f)
{
    int rc = GB_OK;
    char **listed = NULL;
    size_t n_listed = 0;
    unsigned char *used = calloc(r->n_top ? r->n_top : 1, 1);   /* consumed as rate/unit/ppr/time */
    if (used == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    /* a name saved twice (some writers append every variable again): MATLAB's load
     * keeps the last, and so do we */
    gb_name_index seen = { 0 };
    for (size_t i = r->n_top; rc == GB_OK && i-- > 0;) {
        const char *nm = r->top[i]->name;
        if (nm == NULL || nm[0] == '\0')
            continue;
        int dup = gb_name_index_put(&seen, nm, i, NULL);
        if (dup == 1)
            used[i] = 1;
        else if (dup != GB_OK)
            rc = dup;
    }
    gb_name_index_free(&seen);
    if (rc != GB_OK) {
        free(used);
        return rc;
    }
    rc = listed_names(r, &listed, &n_listed);
    if (rc == GB_OK && n_listed > 0) {
        size_t idx = 0;
        find_top(r, "channels", &idx);
        used[idx] = 1;
    }
    /* the file-wide rate */
    double file_rate = 0.0;
    const char *file_rate_from = NULL;
    size_t time_len = 0;   /* the rate came from a time vector of this length; 0: a scalar */
    for (size_t i = 0; rc == GB_OK && i < r->n_top; i++) {
        matvar_t *v = r->top[i];
        int is_rate = v->name && name_in(v->name, RATE_NAMES), is_dt = v->name && name_in(v->name, DT_NAMES);
        if (!(is_rate || is_dt) || !is_scalar(v))
            continue;
        double x = 0.0, fs = 0.0;
        rc = scalar_value(r, v, v->name, &x);
        if (rc == GB_OK)
            rc = check_rate(r, v->name, x, is_dt, &fs);
        if (rc != GB_OK)
            break;
        used[i] = 1;
        if (file_rate_from == NULL) {
            file_rate = fs;
            file_rate_from = v->name;
        } else if (fabs(fs - file_rate) > 1e-9 * file_rate) {
            rc = gb_error_set(GB_EDATA, "'%s': '%s' gives %.10g Hz but '%s' gives %.10g Hz", r->path,
                              file_rate_from, file_rate, v->name, fs);
        }
    }
    /* the channels */
    for (size_t i = 0; rc == GB_OK && i < r->n_top; i++) {
        matvar_t *v = r->top[i];
        const char *name = v->name;
        if ((name == NULL || name[0] == '\0') && v->class_type == MAT_C_OPAQUE && !used[i]) {
            /* libmatio does not decode the names of MATLAB's objects (MCOS) */
            note_skipped(f, "(unnamed)", "a MATLAB object");
            f->objects++;
        }
        if (name == NULL || name[0] == '\0' || used[i])
            continue;
        if (n_listed > 0) {
            int listed_here = 0;
            for (size_t k = 0; k < n_listed && !listed_here; k++)
                listed_here = strcmp(listed[k], name) == 0;
            if (!listed_here)
                continue;
        }
        if (v->class_type == MAT_C_STRUCT && v->rank == 2 && numel(v) == 1 && strcmp(name, "meta") != 0) {
            rc = take_struct(r, f, i, opt);
            continue;
        }
        if (!is_numeric_class(v->class_type) || numel(v) < 2) {
            if (v->class_type == MAT_C_CELL)
                note_skipped(f, name, "cell");
            else if (v->class_type == MAT_C_STRUCT)
                note_skipped(f, name, "struct");
            else if (v->class_type == MAT_C_SPARSE)
                note_skipped(f, name, "sparse");
            else if (v->class_type == MAT_C_OPAQUE || v->class_type == MAT_C_OBJECT ||
                     v->class_type == MAT_C_FUNCTION) {
                note_skipped(f, name, "a MATLAB object");
                f->objects++;
            }
            if (n_listed > 0)
                rc = gb_error_set(GB_EDATA, "'%s': listed channel '%s' is not a numeric vector", r->path, name);
            continue;
        }
        if (v->isComplex) {
            note_skipped(f, name, "complex");
            continue;
        }
        if (v->rank != 2 || v->class_type == MAT_C_SPARSE) {
            note_skipped(f, name, "more than 2 dimensions");
            continue;
        }
        rc = check_fits(r, i, v);
        if (rc != GB_OK)
            break;
        /* a uniform time vector gives the rate and is not a channel */
        if (is_vector(v) && n_listed == 0 && name_in(name, TIME_NAMES)) {
            double fs = 0.0;
            int trc = time_rate(r, i, &fs);
            if (file_rate_from == NULL) {
                if ((rc = trc) != GB_OK)
                    break;
                file_rate = fs;
                file_rate_from = name;
                time_len = numel(v);
                used[i] = 1;
                continue;
            }
            if (trc == GB_OK && fabs(fs - file_rate) <= 1e-6 * file_rate) {
                used[i] = 1;
                continue;
            }
            gb_error_clear();
        }
        /* libmatio reads ranges only in v7.3 here (HDF5 hyperslabs, or our own chunk
         * decoding). Its v5 range read (Mat_VarReadData, 1.5.23) ignores the start of a
         * range in some files: every 65536-sample window of a real 1 x N single-precision
         * v5 variable (penway/Gear0, docs/real-recordings.md) came back from its first
         * sample. v5 ranges are therefore read by our own code (v5_range, decided at the
         * first read), v4 whole. */
        const int streamable = r->version == 73;
        if (is_vector(v)) {
            mchan *c = add_chan(f, name, v, i);
            if (c == NULL) { rc = GB_ENOMEM; break; }
            c->stream = streamable;
            continue;
        }
        const size_t d0 = v->dims[0], d1 = v->dims[1];
        const size_t k = d0 < d1 ? d0 : d1;
        if (k > MAX_SPLIT) {
            note_skipped(f, name, "matrix");
            continue;
        }
        for (size_t j = 0; j < k && rc == GB_OK; j++) {
            char sub[600];
            snprintf(sub, sizeof sub, "%s_%zu", name, j + 1);
            mchan *c = add_chan(f, sub, v, i);
            if (c == NULL) { rc = GB_ENOMEM; break; }
            c->col = j;
            c->rows = d0 < d1;
            c->info.length = d0 < d1 ? d1 : d0;
            c->stream = streamable;
        }
    }
    /* no file-wide rate: a vendor's header struct, if it is the only one with a rate
     * field (an explicit --rate comes first) */
    char struct_from[400] = "";
    int struct_cand = 0, struct_used = 0;
    double struct_rate = 0.0;
    if (rc == GB_OK && file_rate_from == NULL && !(opt && opt->rate_hz > 0.0))
        rc = header_struct_rate(r, used, &struct_rate, struct_from, sizeof struct_from, &struct_cand);
    /* each channel's own rate, unit, ppr: NAME_fs/_dt, NAME_unit, NAME_ppr (for a
     * split matrix, its variable's name) */
    for (size_t i = 0; rc == GB_OK && i < f->n; i++) {
        mchan *c = &f->ch[i];
        const char *base = r->top[c->top]->name;
        size_t idx = 0;
        matvar_t *x;
        double v = 0.0;
        if (c->info.sample_rate == 0.0) {
            if (((x = find_suffixed(r, base, "_fs", &idx)) != NULL && is_scalar(x)) ||
                ((x = find_suffixed(r, base, "_sample_rate", &idx)) != NULL && is_scalar(x))) {
                used[idx] = 1;
                if ((rc = scalar_value(r, x, x->name, &v)) == GB_OK)
                    rc = check_rate(r, x->name, v, 0, &c->info.sample_rate);
            } else if ((x = find_suffixed(r, base, "_dt", &idx)) != NULL && is_scalar(x)) {
                used[idx] = 1;
                if ((rc = scalar_value(r, x, x->name, &v)) == GB_OK)
                    rc = check_rate(r, x->name, v, 1, &c->info.sample_rate);
            }
        }
        if (rc == GB_OK && c->unit == NULL && ((x = find_suffixed(r, base, "_unit", &idx)) != NULL ||
                                               (x = find_suffixed(r, base, "_units", &idx)) != NULL) &&
            is_char_row(x)) {
            used[idx] = 1;
            rc = char_value(r, x, x->name, &c->unit);
        }
        if (rc == GB_OK && (x = find_suffixed(r, base, "_ppr", &idx)) != NULL && is_scalar(x)) {
            used[idx] = 1;
            if ((rc = scalar_value(r, x, x->name, &v)) == GB_OK)
                rc = check_ppr(r, x->name, v, &c->info.ppr);
        }
        if (rc == GB_OK && c->info.sample_rate == 0.0) {
            /* a time vector is the time base of the channels of its own length only */
            if (file_rate_from != NULL && (time_len == 0 || time_len == c->info.length)) {
                c->info.sample_rate = file_rate;
            } else if (file_rate_from == NULL && struct_cand == 1) {
                c->info.sample_rate = struct_rate;
                struct_used = 1;
            } else if (file_rate_from == NULL && struct_cand == 2 && gb_io_selected(opt, c->name)) {
                rc = gb_error_set(GB_EDATA, "'%s': channel '%s' carries no sample rate and the structs %s "
                                  "both hold a rate field: give the rate with --rate HZ", r->path, c->name,
                                  struct_from);
            } else if (gb_io_selected(opt, c->name) && file_rate_from != NULL && !(opt && opt->rate_hz > 0.0))
                rc = gb_error_set(GB_EDATA, "'%s': channel '%s' has %zu samples but the time vector '%s' "
                                  "%zu: it is not that channel's time base; give the rate with --rate HZ",
                                  r->path, c->name, c->info.length, file_rate_from, (size_t)time_len);
            else if (rc == GB_OK && c->info.sample_rate == 0.0 && gb_io_selected(opt, c->name))
                rc = gb_io_rate_required(opt, r->path, c->name, &c->info.sample_rate);
        }
        if (rc == GB_OK && c->unit == NULL && (c->unit = strdup("")) == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        c->info.unit = c->unit;
    }
    /* MATLAB timetables: their variables from the file's subsystem */
    if (rc == GB_OK && f->objects > 0)
        rc = take_timetables(r, opt, f);
    /* where that rate came from, for `info` and the JSON's meta */
    if (rc == GB_OK && struct_used)
        rc = add_meta(r, "sample_rate_from", 0, 0.0, struct_from);
    /* two variables giving one channel name (a split matrix next to a NAME_1, a
     * repeated variable) make the file ambiguous */
    for (size_t i = 0; rc == GB_OK && i < f->n; i++)
        for (size_t j = i + 1; rc == GB_OK && j < f->n; j++)
            if (strcmp(f->ch[i].name, f->ch[j].name) == 0)
                rc = gb_error_set(GB_EDATA, "'%s': two variables give channel '%s'", r->path, f->ch[i].name);
    /* the order the file lists */
    if (rc == GB_OK && n_listed > 0) {
        for (size_t k = 0; rc == GB_OK && k < n_listed; k++) {
            size_t at = f->n;
            for (size_t i = k; i < f->n && at == f->n; i++)
                if (strcmp(f->ch[i].name, listed[k]) == 0)
                    at = i;
            if (at == f->n) {
                rc = gb_error_set(GB_EDATA, "'%s': listed channel '%s' is not a numeric vector in the file",
                                  r->path, listed[k]);
            } else if (at != k) {
                mchan t = f->ch[at];
                memmove(&f->ch[k + 1], &f->ch[k], (at - k) * sizeof t);
                f->ch[k] = t;
            }
        }
    }
    /* the metadata: struct `meta`, and the scalars and strings nothing used */
    for (size_t i = 0; rc == GB_OK && i < r->n_top; i++) {
        matvar_t *v = r->top[i];
        if (used[i] || v->name == NULL || v->name[0] == '\0' || (r->mat4_sum && name_in(v->name, MAT4_SUM_NAMES)))
            continue;
        if (strcmp(v->name, "meta") == 0 && v->class_type == MAT_C_STRUCT && numel(v) == 1) {
            rc = read_top(r, i);
            unsigned nf = Mat_VarGetNumberOfFields(v);
            char *const *fields = Mat_VarGetStructFieldnames(v);
            for (unsigned k = 0; rc == GB_OK && fields != NULL && k < nf; k++) {
                if (fields[k] == NULL || fields[k][0] == '\0')
                    continue;
                matvar_t *x = field_of(v, fields[k]);
                double num = 0.0;
                char *s = NULL;
                if (is_scalar(x) && (rc = scalar_value(r, x, fields[k], &num)) == GB_OK)
                    rc = add_meta(r, fields[k], 1, num, NULL);
                else if (rc == GB_OK && is_char_row(x) && (rc = char_value(r, x, fields[k], &s)) == GB_OK)
                    rc = add_meta(r, fields[k], 0, 0.0, s);
                free(s);
            }
        } else if (is_scalar(v)) {
            double num = 0.0;
            if ((rc = check_fits(r, i, v)) == GB_OK && (rc = scalar_value(r, v, v->name, &num)) == GB_OK)
                rc = add_meta(r, v->name, 1, num, NULL);
        } else if (is_char_row(v) && numel(v) > 0) {
            char *s = NULL;
            if ((rc = char_value(r, v, v->name, &s)) == GB_OK)
                rc = add_meta(r, v->name, 0, 0.0, s);
            free(s);
        }
    }
    for (size_t k = 0; k < n_listed; k++)
        free(listed[k]);
    free(listed);
    free(used);
    return rc;
}

static gb_io_reader *open_mat(const char *path, off_t size, const gb_read_options *opt)
{
    unsigned char head[128];
    size_t got = 0;
    FILE *fp = fopen(path, "rb");
    if (fp != NULL) {
        got = fread(head, 1, sizeof head, fp);
        fclose(fp);
    }
    int be = 0, version = header_version(head, got, &be);
    uint64_t first;
    if (version == 0 && v4_header(head, got, &first))
        version = 4;
    if (version == 0) {
        gb_error_set(GB_ENOINPUT, "cannot read '%s': not a MATLAB MAT file", path);
        return NULL;
    }
    /* our v5 files: the CRC-32 in the header text (docs/io.md "MAT files") */
    if (version == 5 && gb_io_mat_sum_check(path, size, head, got) != GB_OK)
        return NULL;
    /* our v4 files: the CRC-32 in their last variable (docs/io.md "MAT files") */
    if (version == 4 && gb_io_mat4_sum_check(path, size, head, got) != GB_OK)
        return NULL;
    /* our v7.3 files: every object header, compact variable and chunk index checked
     * first (the chunks' Fletcher-32 as they are read) */
    if (version == 73 && gb_io_mat73_ours(head, got) && gb_io_mat73_verify(path, size, NULL) != GB_OK)
        return NULL;
    mat_reader *r = calloc(1, sizeof *r);
    if (r == NULL || (r->path = strdup(path)) == NULL) {
        free(r);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    r->version = version;
    r->big_endian = be;
    if (version == 4) {   /* checked above: its two variables are the checksum's */
        unsigned char ann[128];
        const size_t na = gb_io_mat4_sum_announce(ann);
        r->mat4_sum = got >= na && memcmp(head, ann, na) == 0;
    }
    if (version == 5 && got >= 124)
        for (int k = 0; k < 8; k++)
            r->subsys_offset |= (uint64_t)head[116 + (be ? k : 7 - k)] << (8 * (7 - k));
    r->locked = version == 73;
    r->h5 = -1;
    r->fd = -1;
    r->file_size = size;
    int rc = GB_OK;
    if (version != 73)
        rc = walk_elements(path, (uint64_t)size, version, be, &r->el, &r->n_el);
    if (rc == GB_OK && version == 5 && r->n_el == 0)
        rc = gb_error_set(GB_EDATA, "'%s': a MAT v5 file without variables", path);
    lock(r);
    if (rc == GB_OK) {
        r->mat = Mat_Open(path, MAT_ACC_RDONLY);
        if (r->mat == NULL)
            rc = gb_error_set(GB_EDATA, "cannot read '%s' as MAT v%s: %s", path,
                              version == 73 ? "7.3" : version == 5 ? "5" : "4",
                              mat_log[0] ? mat_log : "libmatio cannot open it (corrupt or truncated)");
    }
    if (rc == GB_OK) {
        enum mat_ft ft = Mat_GetVersion(r->mat);
        int got_version = ft == MAT_FT_MAT73 ? 73 : ft == MAT_FT_MAT5 ? 5 : 4;
        if (got_version != version)
            rc = gb_error_set(GB_EDATA, "cannot read '%s': libmatio reads it as another MAT version", path);
    }
    size_t cap = 0;
    while (rc == GB_OK) {
        mat_log_critical = 0;
        matvar_t *v = Mat_VarReadNextInfo(r->mat);
        if (v == NULL)
            break;
        if (r->n_top == cap) {
            size_t nc = cap ? 2 * cap : 16;
            matvar_t **g = r->n_top >= MAX_VARS ? NULL : realloc(r->top, nc * sizeof *g);
            if (g == NULL) {
                Mat_VarFree(v);
                rc = r->n_top >= MAX_VARS ? gb_error_set(GB_EDATA, "'%s': more than %d variables", path, MAX_VARS)
                                          : gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            r->top = g;
            cap = nc;
        }
        r->top[r->n_top++] = v;
        if (r->el != NULL && r->n_top > r->n_el)
            rc = gb_error_set(GB_EDATA, "'%s': libmatio finds more variables than the file holds", path);
    }
    if (rc == GB_OK && r->el != NULL && r->n_top < r->n_el)
        rc = gb_error_set(GB_EDATA, "'%s': variable %zu (at byte %llu) is unreadable: %s", path, r->n_top + 1,
                          (unsigned long long)r->el[r->n_top].offset,
                          mat_log[0] ? mat_log : "corrupt");
    found f = { 0 };
    if (rc == GB_OK && ((r->struct_read = calloc(r->n_top ? r->n_top : 1, 1)) == NULL ||
                        (r->consumed = calloc(r->n_top ? r->n_top : 1, 1)) == NULL))
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK)
        rc = find_channels(r, opt, &f);
    unlock(r);
    r->ch = f.ch;
    r->n_ch = f.n;
    if (rc == GB_OK && f.n == 0)
        rc = gb_error_set(GB_EDATA, "'%s': no numeric vector variable to read as a channel%s%s%s%s", path,
                          f.used ? " (not channels: " : "", f.skipped, f.used ? ")" : "",
                          f.objects ? "; a MATLAB object such as a table or timetable (what the Data "
                          "Acquisition Toolbox returns) is stored in a layout only MATLAB reads: in "
                          "MATLAB, save its variables as plain vectors with the rate, e.g. "
                          "s = table2struct(T, 'ToScalar', true); s.fs = 1/seconds(T.Properties.TimeStep); "
                          "save('out.mat', '-struct', 's')" : "");
    /* the selection: every requested name must exist, then keep only those */
    if (rc == GB_OK) {
        const char **names = malloc(f.n * sizeof *names);
        if (names == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        } else {
            for (size_t i = 0; i < f.n; i++)
                names[i] = f.ch[i].name;
            rc = gb_io_selection_missing(opt, path, names, f.n);
            free(names);
        }
    }
    if (rc == GB_OK) {
        size_t kept = 0;
        for (size_t i = 0; i < r->n_ch; i++) {
            if (gb_io_selected(opt, r->ch[i].name)) {
                r->ch[kept++] = r->ch[i];
            } else {
                free(r->ch[i].name);
                free(r->ch[i].unit);
                free(r->ch[i].cache);
            }
        }
        r->n_ch = kept;
        r->infos = calloc(kept ? kept : 1, sizeof *r->infos);
        if (r->infos == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t i = 0; rc == GB_OK && i < kept; i++) {
            r->ch[i].info.name = r->ch[i].name;
            r->ch[i].info.unit = r->ch[i].unit;
            r->infos[i] = r->ch[i].info;
        }
    }
    if (rc != GB_OK) {
        reader_free(r);
        return NULL;
    }
    r->base = (gb_io_reader){ .ops = &mat_ops, .n = r->n_ch, .ch = r->infos };
    return &r->base;
}

/* ---- writing ---- */

/* A MATLAB identifier: a letter, then letters, digits, underscores; at most 63. */
static int is_identifier(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n > 63 || !isalpha((unsigned char)s[0]))
        return 0;
    for (size_t k = 1; k < n; k++)
        if (!isalnum((unsigned char)s[k]) && s[k] != '_')
            return 0;
    return 1;
}

static int name_taken(const gb_recording *rec, const char *name)
{
    return gb_recording_find(rec, name) >= 0;
}

/* The names the writer adds must not be channels: fs, channels, meta, NAME_fs,
 * NAME_unit, NAME_ppr; in v4 the checksum's two variables either (checksum.h). */
static int check_write_names(const gb_recording *rec, const char *path, int version, int *one_rate)
{
    const size_t n = gb_recording_count(rec);
    *one_rate = 1;
    gb_channel c0;
    for (size_t i = 0; i < n; i++) {
        gb_channel c;
        gb_recording_channel(rec, i, &c);
        if (i == 0)
            c0 = c;
        else if (c.sample_rate != c0.sample_rate)
            *one_rate = 0;
        if (!is_identifier(c.name))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel name '%s' is not a MATLAB variable "
                                "name (a letter, then letters, digits or '_', at most 63)", path, c.name);
        if (strcmp(c.name, "channels") == 0 || strcmp(c.name, "meta") == 0 || name_in(c.name, RATE_NAMES) ||
            name_in(c.name, DT_NAMES) || (version == 4 && name_in(c.name, MAT4_SUM_NAMES)))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel name '%s' is a name the MAT layout "
                                "uses for itself", path, c.name);
        static const char *const suffixes[] = { "_fs", "_unit", "_ppr", NULL };
        for (size_t k = 0; suffixes[k] != NULL; k++) {
            size_t l = strlen(c.name), sl = strlen(suffixes[k]);
            if (l > sl && strcmp(c.name + l - sl, suffixes[k]) == 0) {
                char basename[64];
                snprintf(basename, sizeof basename, "%.*s", (int)(l - sl), c.name);
                if (name_taken(rec, basename))
                    return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' would read back as the "
                                        "%s of channel '%s'", path, c.name, suffixes[k] + 1, basename);
            }
        }
    }
    for (size_t i = 0; i < gb_recording_meta_count(rec); i++) {
        int is_number;
        const char *key = gb_recording_meta_key(rec, i, &is_number);
        if (!is_identifier(key))
            return gb_error_set(GB_EINVAL, "cannot write '%s': metadata key '%s' is not a MATLAB name", path, key);
        if (version == 4 && (name_taken(rec, key) || strcmp(key, "channels") == 0 || name_in(key, RATE_NAMES) ||
                             name_in(key, DT_NAMES) || name_in(key, MAT4_SUM_NAMES)))
            return gb_error_set(GB_EINVAL, "cannot write '%s': metadata key '%s' collides with a variable "
                                "of the MAT v4 layout", path, key);
    }
    return GB_OK;
}

/* (column_writer.h) check_write_names for the streamed v5 writer: channels without their
 * samples and, at finish, the metadata's keys (meta may be NULL). */
int gb_io_mat_check_names(const gb_channel *ch, size_t n, const gb_recording *meta, const char *path,
                          int version, int *one_rate)
{
    static const double zero[1] = { 0.0 };
    gb_recording *r = gb_recording_create();
    int rc = r == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    for (size_t i = 0; rc == GB_OK && i < n; i++)
        rc = gb_recording_add(r, ch[i].name, ch[i].unit, ch[i].sample_rate, zero, 1);
    if (rc == GB_OK && meta != NULL)
        rc = gb_recording_meta_copy(r, meta);
    if (rc == GB_OK)
        rc = check_write_names(r, path, version, one_rate);
    gb_recording_destroy(r);
    return rc;
}

static int write_mat(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    int version = opt->mat_version == 0 ? 5 : opt->mat_version;
    if (version != 4 && version != 5 && version != 73)
        return gb_error_set(GB_EINVAL, "MAT version %d is not 4, 5 or 73 (7.3)", opt->mat_version);
    const size_t n = gb_recording_count(rec);
    if (n == 0)
        return gb_error_set(GB_EINVAL, "cannot write '%s': the recording has no channels", path);
    int one_rate;
    int rc = check_write_names(rec, path, version, &one_rate);
    if (rc != GB_OK)
        return rc;
    for (size_t i = 0; i < n; i++) {
        gb_channel c;
        gb_recording_channel(rec, i, &c);
        if (c.length < 2)
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has %zu sample%s; a MAT channel "
                                "is a vector of at least 2", path, c.name, c.length, c.length == 1 ? "" : "s");
    }
    /* every version written by gearbench a block at a time, with its checksum: v5
     * (mat_writer.c), v7.3 with HDF5 (mat73_writer.c), v4 (mat4_writer.c) */
    return gb_io_columns_write(version == 5 ? &gb_io_mat5_columns : version == 73 ? &gb_io_mat73_columns
                               : &gb_io_mat4_columns, rec, path, opt);
}

static const char *const mat_extensions[] = { ".mat", NULL };

const gb_io_driver gb_io_driver_mat = {
    .name = "mat",
    .format = GB_FORMAT_MAT,
    .what = "MATLAB MAT v4/v5/v7.3",
    .probe = probe_mat,
    .open = open_mat,
    .write = write_mat,
    .extensions = mat_extensions,
    .isolate = 1,
};
