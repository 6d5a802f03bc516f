/* NI TDMS recordings, read and written by our own code after NI's published "TDMS File
 * Format Internal Structure" (no Debian package reads TDMS). A file is a chain of
 * segments: a 28-byte lead-in (tag "TDSm", table-of-contents mask, version 4712/4713,
 * offsets of the next segment and of the raw data), metadata (objects '/', '/'Group',
 * '/'Group'/'Channel'' with a raw data index and properties) and raw data (chunks of
 * every listed channel's values, contiguous or interleaved, little- or big-endian).
 * Open walks the segments once and keeps, per channel, an index of where its values
 * lie (file offset, values per chunk, chunks, strides); read serves any range from it
 * with pread, so a file is never held whole. Every size the file claims is checked
 * against the file's own size before it is used. docs/io.md describes the rules. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "recording_internal.h"
#include "driver.h"
#include "byte_buffer.h"
#include "checksum.h"
#include "column_writer.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

enum { LEAD_IN = 28 };

/* The checksum of the files we write (docs/io.md "NI TDMS"): a file property in the first
 * segment that says a checksum segment ends the file, and that last segment of 80 bytes. */
#define SUM_DIRECTIVE "gearbench_checksum"
#define SUM_DIRECTIVE_VALUE "crc32 in the last segment"
#define SUM_TRAILER_NAME "gearbench_crc32"
enum { SUM_TRAILER = 80 };
enum {
    TOC_META = 1u << 1,
    TOC_NEWOBJ = 1u << 2,
    TOC_RAW = 1u << 3,
    TOC_INTERLEAVED = 1u << 5,
    TOC_BIGENDIAN = 1u << 6,
    TOC_DAQMX = 1u << 7    /* DAQmx data are told by their raw data index tag instead */
};
enum {
    T_VOID = 0, T_I8 = 1, T_I16 = 2, T_I32 = 3, T_I64 = 4, T_U8 = 5, T_U16 = 6, T_U32 = 7,
    T_U64 = 8, T_F32 = 9, T_F64 = 10, T_EXT = 11, T_F32U = 0x19, T_F64U = 0x1A, T_EXTU = 0x1B,
    T_STRING = 0x20, T_BOOL = 0x21, T_TIME = 0x44, T_FIXED = 0x4F, T_CPLX8 = 0x08000C,
    T_CPLX16 = 0x10000D, T_DAQMX = 0xFFFFFFFFu
};
#define IDX_NONE 0xFFFFFFFFu
#define IDX_SAME 0x00000000u
#define IDX_DAQMX_FORMAT 0x00001269u   /* NI writes it as the bytes 69 12 00 00 */
#define IDX_DAQMX_DIGITAL 0x0000126Au  /* the bytes 6A 12 00 00 */
/* Seconds from 1904-01-01 (TDMS's epoch) to 1970-01-01. */
#define TDMS_EPOCH_TO_UNIX 2082844800LL

/* Bytes of one value of a TDS type; 0 for strings and types without a fixed size. */
static unsigned type_size(uint32_t t)
{
    switch (t) {
    case T_I8: case T_U8: case T_BOOL: return 1;
    case T_I16: case T_U16: return 2;
    case T_I32: case T_U32: case T_F32: case T_F32U: return 4;
    case T_I64: case T_U64: case T_F64: case T_F64U: case T_CPLX8: return 8;
    case T_EXT: case T_EXTU: case T_TIME: case T_CPLX16: return 16;
    default: return 0;
    }
}

/* Samples gearbench reads: integers, floats, booleans (0/1). */
static int type_numeric(uint32_t t)
{
    return (t >= T_I8 && t <= T_F64) || t == T_F32U || t == T_F64U || t == T_BOOL;
}

static const char *type_name(uint32_t t)
{
    switch (t) {
    case T_STRING: return "strings";
    case T_TIME: return "timestamps";
    case T_CPLX8: case T_CPLX16: return "complex numbers";
    case T_EXT: case T_EXTU: return "extended-precision floats";
    default: return "values";
    }
}

/* ---- byte order ---- */

static int host_big_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 0;
}

static uint16_t rd16(const unsigned char *p, int swap)
{
    uint16_t v;
    memcpy(&v, p, 2);
    return swap ? __builtin_bswap16(v) : v;
}

static uint32_t rd32(const unsigned char *p, int swap)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return swap ? __builtin_bswap32(v) : v;
}

static uint64_t rd64(const unsigned char *p, int swap)
{
    uint64_t v;
    memcpy(&v, p, 8);
    return swap ? __builtin_bswap64(v) : v;
}

/* One value of a numeric type at p (the caller checked the bytes are there). */
static double value_at(const unsigned char *p, uint32_t t, int swap)
{
    switch (t) {
    case T_I8: return (double)(int8_t)p[0];
    case T_U8: case T_BOOL: return (double)p[0];
    case T_I16: return (double)(int16_t)rd16(p, swap);
    case T_U16: return (double)rd16(p, swap);
    case T_I32: return (double)(int32_t)rd32(p, swap);
    case T_U32: return (double)rd32(p, swap);
    case T_I64: return (double)(int64_t)rd64(p, swap);
    case T_U64: return (double)rd64(p, swap);
    case T_F32: case T_F32U: {
        uint32_t u = rd32(p, swap);
        float f;
        memcpy(&f, &u, 4);
        return (double)f;
    }
    case T_F64: case T_F64U: {
        uint64_t u = rd64(p, swap);
        double d;
        memcpy(&d, &u, 8);
        return d;
    }
    default: return NAN;
    }
}

/* out[k] = value k of n, `stride` bytes apart from src. The type switch is outside
 * the loops so that each loop is one load, maybe a swap, and a conversion. out may
 * overlap src when it starts at or before src with stride <= 8 (the in-place
 * widening of read_contiguous): value k is loaded before out[k] is stored. */
#define DECODE_LOOP(EXPR)                                          \
    do {                                                           \
        for (size_t k = 0; k < n; k++) {                           \
            const unsigned char *p = src + k * stride;             \
            out[k] = (EXPR);                                       \
        }                                                          \
    } while (0)

static void decode(const unsigned char *src, size_t stride, size_t n, uint32_t t, int swap, double *out)
{
    switch (t) {
    case T_I8: DECODE_LOOP((double)(int8_t)p[0]); break;
    case T_U8: case T_BOOL: DECODE_LOOP((double)p[0]); break;
    case T_I16:
        if (swap) DECODE_LOOP((double)(int16_t)rd16(p, 1)); else DECODE_LOOP((double)(int16_t)rd16(p, 0));
        break;
    case T_U16:
        if (swap) DECODE_LOOP((double)rd16(p, 1)); else DECODE_LOOP((double)rd16(p, 0));
        break;
    case T_I32:
        if (swap) DECODE_LOOP((double)(int32_t)rd32(p, 1)); else DECODE_LOOP((double)(int32_t)rd32(p, 0));
        break;
    case T_U32:
        if (swap) DECODE_LOOP((double)rd32(p, 1)); else DECODE_LOOP((double)rd32(p, 0));
        break;
    case T_I64:
        if (swap) DECODE_LOOP((double)(int64_t)rd64(p, 1)); else DECODE_LOOP((double)(int64_t)rd64(p, 0));
        break;
    case T_U64:
        if (swap) DECODE_LOOP((double)rd64(p, 1)); else DECODE_LOOP((double)rd64(p, 0));
        break;
    case T_F32: case T_F32U:
        if (swap) {
            DECODE_LOOP(value_at(p, T_F32, 1));
        } else {
            for (size_t k = 0; k < n; k++) {
                float f;
                memcpy(&f, src + k * stride, 4);
                out[k] = (double)f;
            }
        }
        break;
    case T_F64: case T_F64U:
        if (swap) {
            DECODE_LOOP(value_at(p, T_F64, 1));
        } else {
            for (size_t k = 0; k < n; k++)
                memcpy(&out[k], src + k * stride, 8);
        }
        break;
    default:
        for (size_t k = 0; k < n; k++)
            out[k] = NAN;
    }
}

/* ---- what a file holds ---- */

typedef struct prop {
    char *name;
    int is_number;
    double num;
    char *str;        /* strings and timestamps (as ISO 8601 text) */
} prop;

/* Where values of one channel lie: n_chunks runs of per_chunk values, `stride` bytes
 * apart, the runs chunk_bytes apart, the first at file offset `off`. */
typedef struct extent {
    uint64_t first;        /* index in the channel of the extent's first value */
    uint64_t off;
    uint64_t per_chunk;
    uint64_t n_chunks;
    uint64_t chunk_bytes;
    uint32_t stride;
    uint32_t type;
    uint8_t swap;
} extent;

typedef struct tobj {
    char *path;
    int depth;             /* 0 root, 1 group, 2 channel */
    char *group, *name;    /* decoded names (NULL above their depth) */
    prop *props;
    size_t n_props, cap_props;
    /* the raw data index as last given */
    int has_index, data_now;
    uint32_t type;
    uint64_t count;        /* values per chunk */
    uint64_t bytes;        /* strings: bytes per chunk */
    int daqmx;
    uint32_t daq_offset;   /* byte offset within the raw buffer's stride */
    uint64_t daq_before;   /* widths of the raw buffers before this one */
    uint32_t daq_width;    /* width of this one */
    uint64_t daq_row;      /* sum of the widths */
    int in_list;           /* in the current segment's object list */
    /* what the channel holds over the file */
    int seen_numeric, seen_other;
    uint32_t other_type;
    long scale_top;        /* highest n of NI_Scale[n]_Scale_Type, -1 none, -2 not looked */
    extent *ext;
    size_t n_ext, cap_ext;
    uint64_t total;
} tobj;

typedef struct scale_step {
    int poly;              /* 1 polynomial, 0 linear */
    double slope, intercept;
    double *coef;          /* polynomial coefficients, lowest order first */
    size_t n_coef;
} scale_step;

typedef struct tdms_chan {
    size_t obj;
    scale_step *steps;     /* applied in order to the raw values */
    size_t n_steps;
    char *name, *unit;
} tdms_chan;

typedef struct tdms_reader {
    gb_io_reader base;
    const char *path;      /* the caller's, for messages during open only */
    char *path_copy;
    int fd;
    uint64_t size;
    tobj *obj;
    size_t n_obj, cap_obj;
    size_t *slot;          /* hash of paths: object index + 1, 0 empty */
    size_t n_slot;
    size_t *list;          /* objects of the current segment, in order */
    size_t n_list, cap_list;
    tdms_chan *chan;       /* [base.n] */
    unsigned char *scratch;
    size_t scratch_cap;
    unsigned char *meta_buf;
    size_t meta_cap;
    size_t *pslot;         /* hash of (object, property name): 2 words a slot, object + 1 and
                              the property's index; object 0 empty */
    size_t n_pslot, n_pused;
} tdms_reader;

/* Bounds that no real file reaches and that keep a crafted one from costing minutes:
 * distinct properties of one object, and file + group properties in all (each becomes
 * a metadata entry, whose store is a list). */
enum { MAX_PROPS_PER_OBJECT = 10000, MAX_META = 20000 };

enum { SCRATCH_BYTES = 1 << 18 };

static void obj_free(tobj *o)
{
    free(o->path);
    free(o->group);
    free(o->name);
    for (size_t k = 0; k < o->n_props; k++) {
        free(o->props[k].name);
        free(o->props[k].str);
    }
    free(o->props);
    free(o->ext);
}

static void tdms_close(gb_io_reader *base)
{
    tdms_reader *r = (tdms_reader *)base;
    if (r->fd >= 0)
        close(r->fd);
    for (size_t i = 0; i < r->n_obj; i++)
        obj_free(&r->obj[i]);
    free(r->obj);
    free(r->slot);
    free(r->list);
    for (size_t i = 0; r->chan != NULL && i < r->base.n; i++) {
        for (size_t s = 0; s < r->chan[i].n_steps; s++)
            free(r->chan[i].steps[s].coef);
        free(r->chan[i].steps);
        free(r->chan[i].name);
        free(r->chan[i].unit);
    }
    free(r->chan);
    free(r->base.ch);
    free(r->scratch);
    free(r->meta_buf);
    free(r->pslot);
    free(r->path_copy);
    free(r);
}

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return GB_OK;
    size_t c = *cap ? *cap : 8;
    while (c < need) {
        if (c > SIZE_MAX / 2 / elem)
            return gb_error_set(GB_ENOMEM, "out of memory");
        c *= 2;
    }
    void *q = realloc(*p, c * elem);
    if (q == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    *p = q;
    *cap = c;
    return GB_OK;
}

static int seg_error(const tdms_reader *r, uint64_t seg, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int seg_error(const tdms_reader *r, uint64_t seg, const char *fmt, ...)
{
    char msg[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return gb_error_set(GB_EDATA, "'%s': TDMS segment at byte %llu: %s", r->path,
                        (unsigned long long)seg, msg);
}

/* ---- objects by path ---- */

static uint64_t hash_path(const char *s, size_t n)
{
    uint64_t h = 1469598103934665603ULL;
    for (size_t k = 0; k < n; k++)
        h = (h ^ (unsigned char)s[k]) * 1099511628211ULL;
    return h;
}

static int rehash(tdms_reader *r)
{
    size_t n = r->n_slot ? 2 * r->n_slot : 64;
    size_t *s = calloc(n, sizeof *s);
    if (s == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < r->n_obj; i++) {
        size_t h = (size_t)hash_path(r->obj[i].path, strlen(r->obj[i].path)) & (n - 1);
        while (s[h] != 0)
            h = (h + 1) & (n - 1);
        s[h] = i + 1;
    }
    free(r->slot);
    r->slot = s;
    r->n_slot = n;
    return GB_OK;
}

/* Decode a TDMS path into its names: '/' root, '/'g'' group, '/'g'/'c'' channel,
 * '' inside quotes standing for one quote. -1 when it is not of that form. */
static int parse_path(const char *s, size_t n, char **group, char **name)
{
    if (n == 0 || s[0] != '/')
        return -1;
    if (n == 1)
        return 0;
    char *parts[2] = { NULL, NULL };
    int depth = 0;
    size_t k = 1;
    for (;;) {
        if (depth == 2 || k >= n || s[k] != '\'')
            goto bad;
        char *out = malloc(n);
        if (out == NULL)
            goto bad;
        size_t m = 0;
        k++;
        for (;;) {
            if (k >= n) {
                free(out);
                goto bad;
            }
            if (s[k] == '\'') {
                if (k + 1 < n && s[k + 1] == '\'') {
                    out[m++] = '\'';
                    k += 2;
                    continue;
                }
                k++;
                break;
            }
            out[m++] = s[k++];
        }
        out[m] = '\0';
        parts[depth++] = out;
        if (k == n)
            break;
        if (s[k] != '/')
            goto bad;
        k++;
    }
    *group = parts[0];
    *name = parts[1];
    return depth;
bad:
    free(parts[0]);
    free(parts[1]);
    return -1;
}

/* The object of path s[n], created when new. */
static int find_object(tdms_reader *r, uint64_t seg, const char *s, size_t n, size_t *index)
{
    if (r->n_slot == 0 && rehash(r) != GB_OK)
        return GB_ENOMEM;
    size_t h = (size_t)hash_path(s, n) & (r->n_slot - 1);
    while (r->slot[h] != 0) {
        const tobj *o = &r->obj[r->slot[h] - 1];
        if (strlen(o->path) == n && memcmp(o->path, s, n) == 0) {
            *index = r->slot[h] - 1;
            return GB_OK;
        }
        h = (h + 1) & (r->n_slot - 1);
    }
    if (memchr(s, '\0', n) != NULL)
        return seg_error(r, seg, "an object path holds a NUL byte");
    tobj o = { 0 };
    o.scale_top = -2;
    o.depth = parse_path(s, n, &o.group, &o.name);
    if (o.depth < 0)
        return seg_error(r, seg, "object path \"%.*s\" is not of the form /'group'/'channel'",
                         (int)(n < 200 ? n : 200), s);
    if ((o.path = malloc(n + 1)) == NULL || grow((void **)&r->obj, &r->cap_obj, r->n_obj + 1, sizeof o) != GB_OK) {
        obj_free(&o);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    memcpy(o.path, s, n);
    o.path[n] = '\0';
    r->obj[r->n_obj] = o;
    r->slot[h] = r->n_obj + 1;
    *index = r->n_obj++;
    if (2 * r->n_obj > r->n_slot)
        return rehash(r);
    return GB_OK;
}

static const prop *prop_find(const tobj *o, const char *name)
{
    for (size_t k = 0; k < o->n_props; k++)
        if (strcmp(o->props[k].name, name) == 0)
            return &o->props[k];
    return NULL;
}

/* ---- metadata ---- */

typedef struct cur {
    const unsigned char *p, *end;
    int swap;
} cur;

static int cur_u32(cur *c, uint32_t *v)
{
    if (c->end - c->p < 4)
        return -1;
    *v = rd32(c->p, c->swap);
    c->p += 4;
    return 0;
}

static int cur_u64(cur *c, uint64_t *v)
{
    if (c->end - c->p < 8)
        return -1;
    *v = rd64(c->p, c->swap);
    c->p += 8;
    return 0;
}

/* A length-prefixed string, pointing into the buffer. */
static int cur_str(cur *c, const char **s, size_t *n)
{
    uint32_t len;
    if (cur_u32(c, &len) != 0 || (uint64_t)(c->end - c->p) < len)
        return -1;
    *s = (const char *)c->p;
    *n = len;
    c->p += len;
    return 0;
}

static char *dup_n(const char *s, size_t n)
{
    char *d = malloc(n + 1);
    if (d != NULL) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

/* A TDMS timestamp (seconds since 1904-01-01 UTC and 2^-64 fractions) as ISO 8601. */
static void format_time(int64_t sec, uint64_t frac, char *buf, size_t n)
{
    const double f = (double)frac * 0x1p-64;
    struct tm tm;
    if (sec > INT64_MIN + TDMS_EPOCH_TO_UNIX && sec < INT64_MAX / 2) {
        const time_t t = (time_t)(sec - TDMS_EPOCH_TO_UNIX);
        if (gmtime_r(&t, &tm) != NULL && tm.tm_year > -1900 && tm.tm_year < 9000) {
            char us[16];
            snprintf(us, sizeof us, "%.6f", f);   /* "0.123456" (or "1.000000") */
            if (us[0] == '1')
                snprintf(us, sizeof us, "0.999999");
            snprintf(buf, n, "%04d-%02d-%02dT%02d:%02d:%02d%sZ", tm.tm_year + 1900, tm.tm_mon + 1,
                     tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, us + 1);
            return;
        }
    }
    snprintf(buf, n, "%lld s after 1904-01-01", (long long)sec);
}

/* One property value of type t; *is_number / *num / *str (malloc'd) as it holds. A
 * type that is neither number nor text nor timestamp leaves both unset. */
static int read_value(tdms_reader *r, uint64_t seg, cur *c, uint32_t t, const char *pname,
                      int *is_number, double *num, char **str)
{
    *is_number = 0;
    *str = NULL;
    if (t == T_STRING) {
        const char *s;
        size_t n;
        if (cur_str(c, &s, &n) != 0)
            return seg_error(r, seg, "string property '%s' runs past the metadata's end", pname);
        if ((*str = dup_n(s, n)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        if (strlen(*str) != n) {   /* a NUL inside: keep what precedes it */
            char *t2 = dup_n(*str, strlen(*str));
            free(*str);
            if ((*str = t2) == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
        }
        return GB_OK;
    }
    const unsigned sz = type_size(t);
    if (sz == 0 && t != T_VOID)
        return seg_error(r, seg, "property '%s' has unknown type code 0x%X", pname, (unsigned)t);
    if ((size_t)(c->end - c->p) < sz)
        return seg_error(r, seg, "property '%s' runs past the metadata's end", pname);
    if (t == T_TIME) {
        int64_t sec;
        uint64_t frac;
        if (c->swap == host_big_endian()) {   /* little-endian in the file */
            frac = rd64(c->p, c->swap);
            sec = (int64_t)rd64(c->p + 8, c->swap);
        } else {
            sec = (int64_t)rd64(c->p, c->swap);
            frac = rd64(c->p + 8, c->swap);
        }
        char buf[64];
        format_time(sec, frac, buf, sizeof buf);
        if ((*str = dup_n(buf, strlen(buf))) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
    } else if (type_numeric(t)) {
        *is_number = 1;
        *num = value_at(c->p, t, c->swap);
    }
    c->p += sz;
    return GB_OK;
}

static size_t prop_hash(size_t oi, const char *name, size_t n, size_t mask)
{
    return (size_t)(hash_path(name, n) ^ ((uint64_t)(oi + 1) * 0x9E3779B97F4A7C15ULL)) & mask;
}

static int prop_rehash(tdms_reader *r)
{
    const size_t n = r->n_pslot ? 2 * r->n_pslot : 256;
    size_t *t = calloc(2 * n, sizeof *t);
    if (t == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t oi = 0; oi < r->n_obj; oi++)
        for (size_t k = 0; k < r->obj[oi].n_props; k++) {
            const char *nm = r->obj[oi].props[k].name;
            size_t h = prop_hash(oi, nm, strlen(nm), n - 1);
            while (t[2 * h] != 0)
                h = (h + 1) & (n - 1);
            t[2 * h] = oi + 1;
            t[2 * h + 1] = k;
        }
    free(r->pslot);
    r->pslot = t;
    r->n_pslot = n;
    return GB_OK;
}

/* Set property name[nlen] of object oi (replacing one of that name); takes str. */
static int set_prop(tdms_reader *r, uint64_t seg, size_t oi, const char *name, size_t nlen,
                    int is_number, double num, char *str)
{
    if (2 * (r->n_pused + 1) > r->n_pslot && prop_rehash(r) != GB_OK) {
        free(str);
        return GB_ENOMEM;
    }
    tobj *o = &r->obj[oi];
    size_t h = prop_hash(oi, name, nlen, r->n_pslot - 1);
    while (r->pslot[2 * h] != 0) {
        if (r->pslot[2 * h] == oi + 1) {
            prop *p = &o->props[r->pslot[2 * h + 1]];
            if (strlen(p->name) == nlen && memcmp(p->name, name, nlen) == 0) {
                free(p->str);
                p->is_number = is_number;
                p->num = num;
                p->str = str;
                return GB_OK;
            }
        }
        h = (h + 1) & (r->n_pslot - 1);
    }
    if (o->n_props >= MAX_PROPS_PER_OBJECT) {
        free(str);
        return seg_error(r, seg, "%s has more than %d properties", o->path, MAX_PROPS_PER_OBJECT);
    }
    char *nm = dup_n(name, nlen);
    if (nm == NULL || grow((void **)&o->props, &o->cap_props, o->n_props + 1, sizeof *o->props) != GB_OK) {
        free(nm);
        free(str);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    o->props[o->n_props] = (prop){ .name = nm, .is_number = is_number, .num = num, .str = str };
    r->pslot[2 * h] = oi + 1;
    r->pslot[2 * h + 1] = o->n_props++;
    r->n_pused++;
    return GB_OK;
}

/* Note which kinds of values a channel holds; only numeric channels get extents. */
static int note_type(tobj *o, uint32_t t)
{
    if (type_numeric(t)) {
        o->seen_numeric = 1;
        return 1;
    }
    o->seen_other = 1;
    o->other_type = t;
    return 0;
}

/* The DAQmx part of a raw data index (after the index tag): one format-changing
 * scaler per channel and one raw buffer width, as DAQmx writes for analog input. */
static int read_daqmx_index(tdms_reader *r, uint64_t seg, cur *c, tobj *o, uint32_t tag)
{
    if (tag == IDX_DAQMX_DIGITAL)
        return seg_error(r, seg, "channel %s holds DAQmx digital line data, which gearbench "
                         "does not read", o->path);
    uint32_t type, dim, n_scalers, n_widths;
    uint64_t count;
    if (cur_u32(c, &type) != 0 || cur_u32(c, &dim) != 0 || cur_u64(c, &count) != 0 ||
        cur_u32(c, &n_scalers) != 0)
        return seg_error(r, seg, "the DAQmx data index of %s is cut short", o->path);
    if (dim != 1)
        return seg_error(r, seg, "channel %s has array dimension %u (TDMS allows 1)", o->path, (unsigned)dim);
    if (n_scalers != 1)
        return seg_error(r, seg, "channel %s has %u DAQmx scalers; gearbench reads channels "
                         "with one format-changing scaler", o->path, (unsigned)n_scalers);
    uint32_t s_type, s_buffer, s_offset, s_bitmap, s_id;
    if (cur_u32(c, &s_type) != 0 || cur_u32(c, &s_buffer) != 0 || cur_u32(c, &s_offset) != 0 ||
        cur_u32(c, &s_bitmap) != 0 || cur_u32(c, &s_id) != 0 || cur_u32(c, &n_widths) != 0)
        return seg_error(r, seg, "the DAQmx scaler of %s is cut short", o->path);
    (void)s_bitmap;
    (void)s_id;
    /* the scaler's type is DAQmx's own enumeration, not a TDS type code */
    static const uint32_t daqmx_type[10] = { T_U8, T_I8, T_U16, T_I16, T_U32, T_I32, T_U64, T_I64,
                                             T_F32, T_F64 };
    if (s_type >= 10)
        return seg_error(r, seg, "channel %s: DAQmx scaler type code %u is not a number type "
                         "gearbench reads", o->path, (unsigned)s_type);
    s_type = daqmx_type[s_type];
    if ((uint64_t)(c->end - c->p) / 4 < n_widths)
        return seg_error(r, seg, "the DAQmx raw buffer widths of %s run past the metadata's end", o->path);
    if (s_buffer >= n_widths)
        return seg_error(r, seg, "channel %s names DAQmx raw buffer %u of %u", o->path,
                         (unsigned)s_buffer, (unsigned)n_widths);
    uint64_t before = 0, row = 0;
    uint32_t width = 0;
    for (uint32_t k = 0; k < n_widths; k++) {
        uint32_t w = 0;
        cur_u32(c, &w);
        if (k < s_buffer)
            before += w;
        if (k == s_buffer)
            width = w;
        row += w;
    }
    if ((uint64_t)s_offset + type_size(s_type) > width)
        return seg_error(r, seg, "channel %s: its DAQmx value (%u bytes at offset %u) does not "
                         "fit the raw buffer width %u", o->path, type_size(s_type),
                         (unsigned)s_offset, (unsigned)width);
    note_type(o, s_type);
    o->has_index = 1;
    o->data_now = 1;
    o->daqmx = 1;
    o->type = s_type;
    o->count = count;
    o->bytes = 0;
    o->daq_offset = s_offset;
    o->daq_before = before;
    o->daq_width = width;
    o->daq_row = row;
    return GB_OK;
}

static int read_raw_index(tdms_reader *r, uint64_t seg, cur *c, tobj *o)
{
    uint32_t tag;
    if (cur_u32(c, &tag) != 0)
        return seg_error(r, seg, "the raw data index of %s is cut short", o->path);
    if (tag == IDX_NONE) {
        o->data_now = 0;
        return GB_OK;
    }
    if (tag == IDX_SAME) {
        if (!o->has_index)
            return seg_error(r, seg, "%s reuses the previous segment's raw data index, but it "
                             "never had one", o->path);
        o->data_now = 1;
        return GB_OK;
    }
    if (o->depth != 2)
        return seg_error(r, seg, "%s is not a channel but has raw data", o->path);
    if (tag == IDX_DAQMX_FORMAT || tag == IDX_DAQMX_DIGITAL)
        return read_daqmx_index(r, seg, c, o, tag);
    /* the length counts itself: 20 bytes for fixed-size types, 28 for strings */
    if (tag < 20 || (uint64_t)(c->end - c->p) < tag - 4)
        return seg_error(r, seg, "the raw data index of %s (%u bytes) does not fit the metadata",
                         o->path, (unsigned)tag);
    cur in = { c->p, c->p + (tag - 4), c->swap };
    c->p += tag - 4;
    uint32_t type = 0, dim = 0;
    uint64_t count = 0, bytes = 0;
    cur_u32(&in, &type);
    cur_u32(&in, &dim);
    cur_u64(&in, &count);
    if (dim != 1)
        return seg_error(r, seg, "channel %s has array dimension %u (TDMS allows 1)", o->path, (unsigned)dim);
    if (type == T_STRING) {
        if (cur_u64(&in, &bytes) != 0)
            return seg_error(r, seg, "the string data index of %s lacks its size", o->path);
    } else if (type_size(type) == 0) {
        if (type == T_FIXED)
            return seg_error(r, seg, "channel %s holds fixed-point values, which gearbench does "
                             "not read", o->path);
        return seg_error(r, seg, "channel %s has unknown data type code 0x%X", o->path, (unsigned)type);
    }
    note_type(o, type);
    o->has_index = 1;
    o->data_now = 1;
    o->daqmx = 0;
    o->type = type;
    o->count = count;
    o->bytes = bytes;
    return GB_OK;
}

static int parse_meta(tdms_reader *r, uint64_t seg, const unsigned char *buf, size_t n, int swap,
                      uint32_t toc)
{
    cur c = { buf, buf + n, swap };
    uint32_t n_obj;
    if (cur_u32(&c, &n_obj) != 0)
        return seg_error(r, seg, "the metadata is cut short");
    if (toc & TOC_NEWOBJ) {
        for (size_t k = 0; k < r->n_list; k++)
            r->obj[r->list[k]].in_list = 0;
        r->n_list = 0;
    }
    for (uint32_t k = 0; k < n_obj; k++) {
        const char *ps;
        size_t pn;
        if (cur_str(&c, &ps, &pn) != 0)
            return seg_error(r, seg, "object %u of %u runs past the metadata's end", (unsigned)k,
                             (unsigned)n_obj);
        size_t oi = 0;
        int rc = find_object(r, seg, ps, pn, &oi);
        if (rc != GB_OK)
            return rc;
        tobj *o = &r->obj[oi];
        if ((rc = read_raw_index(r, seg, &c, o)) != GB_OK)
            return rc;
        if (!o->in_list) {
            /* new in the list; one carried over from the previous segment keeps its place */
            if (grow((void **)&r->list, &r->cap_list, r->n_list + 1, sizeof *r->list) != GB_OK)
                return GB_ENOMEM;
            r->list[r->n_list++] = oi;
            o->in_list = 1;
        }
        uint32_t n_props;
        if (cur_u32(&c, &n_props) != 0)
            return seg_error(r, seg, "the properties of %s are cut short", o->path);
        for (uint32_t q = 0; q < n_props; q++) {
            const char *nm;
            size_t nn;
            uint32_t t;
            if (cur_str(&c, &nm, &nn) != 0 || cur_u32(&c, &t) != 0)
                return seg_error(r, seg, "property %u of %s runs past the metadata's end",
                                 (unsigned)q, o->path);
            char pname[80];
            snprintf(pname, sizeof pname, "%.*s", (int)(nn < 64 ? nn : 64), nm);
            int is_number;
            double num = 0.0;
            char *str;
            if ((rc = read_value(r, seg, &c, t, pname, &is_number, &num, &str)) != GB_OK)
                return rc;
            if ((is_number || str != NULL) && memchr(nm, '\0', nn) == NULL) {
                if ((rc = set_prop(r, seg, oi, nm, nn, is_number, num, str)) != GB_OK)
                    return rc;
            } else {
                free(str);
            }
        }
    }
    return GB_OK;
}

/* ---- raw data ---- */

static int add_extent(tobj *o, extent e)
{
    if (e.per_chunk == 0 || e.n_chunks == 0)
        return GB_OK;
    e.first = o->total;
    if (o->n_ext > 0) {
        extent *p = &o->ext[o->n_ext - 1];
        /* a run that continues the last one joins it */
        if (p->n_chunks == 1 && e.n_chunks == 1 && p->stride == e.stride && p->type == e.type &&
            p->swap == e.swap && p->off + p->per_chunk * p->stride == e.off) {
            p->per_chunk += e.per_chunk;
            o->total += e.per_chunk;
            return GB_OK;
        }
    }
    if (grow((void **)&o->ext, &o->cap_ext, o->n_ext + 1, sizeof e) != GB_OK)
        return GB_ENOMEM;
    o->ext[o->n_ext++] = e;
    o->total += e.per_chunk * e.n_chunks;
    return GB_OK;
}

static int place_raw(tdms_reader *r, uint64_t seg, uint64_t raw, uint64_t raw_len, int truncated,
                     int interleaved, int swap)
{
    /* the objects of this segment that have values, and the chunk size */
    uint64_t chunk = 0, row = 0, count0 = 0;
    int daq = -1;
    size_t with_data = 0;
    for (size_t k = 0; k < r->n_list; k++) {
        tobj *o = &r->obj[r->list[k]];
        if (!o->data_now || !o->has_index || o->count == 0)
            continue;
        if (daq >= 0 && daq != o->daqmx)
            return seg_error(r, seg, "DAQmx and ordinary raw data are mixed in one segment");
        daq = o->daqmx;
        if (o->daqmx) {
            if (with_data == 0) {
                count0 = o->count;
                row = o->daq_row;
                if (row == 0 || count0 > UINT64_MAX / row)
                    return seg_error(r, seg, "DAQmx data of %s claims %llu values of %llu bytes",
                                     o->path, (unsigned long long)count0, (unsigned long long)row);
                chunk = count0 * row;
            } else if (o->count != count0 || o->daq_row != row) {
                return seg_error(r, seg, "DAQmx channels of one segment differ in length or "
                                 "raw buffer width");
            }
        } else {
            uint64_t sz = o->type == T_STRING ? 0 : type_size(o->type);
            if (o->type == T_STRING) {
                if (interleaved)
                    return seg_error(r, seg, "channel %s holds strings in interleaved data", o->path);
                if (o->bytes > raw_len && !truncated)
                    return seg_error(r, seg, "channel %s claims %llu bytes of strings; the segment "
                                     "holds %llu bytes of raw data", o->path,
                                     (unsigned long long)o->bytes, (unsigned long long)raw_len);
                if (o->bytes > UINT64_MAX / 4 || chunk > UINT64_MAX / 4)
                    return seg_error(r, seg, "channel %s claims %llu bytes", o->path,
                                     (unsigned long long)o->bytes);
                chunk += o->bytes;
            } else {
                if (o->count > UINT64_MAX / 64 || chunk > UINT64_MAX / 4)
                    return seg_error(r, seg, "channel %s claims %llu values", o->path,
                                     (unsigned long long)o->count);
                if (interleaved) {
                    if (with_data > 0 && o->count != count0)
                        return seg_error(r, seg, "interleaved channels differ in length (%llu "
                                         "and %llu values)", (unsigned long long)count0,
                                         (unsigned long long)o->count);
                    count0 = o->count;
                    row += sz;
                    if (row > UINT32_MAX)
                        return seg_error(r, seg, "an interleaved row of %llu bytes", (unsigned long long)row);
                }
                chunk += o->count * sz;
            }
        }
        with_data++;
    }
    if (with_data == 0 || chunk == 0)
        return GB_OK;
    if (!truncated && chunk > raw_len) {
        for (size_t k = 0; k < r->n_list; k++) {
            const tobj *o = &r->obj[r->list[k]];
            if (o->data_now && o->has_index && o->count > 0)
                return seg_error(r, seg, "the channels claim %llu bytes per chunk (%s: %llu values) "
                                 "but the segment holds %llu bytes of raw data",
                                 (unsigned long long)chunk, o->path, (unsigned long long)o->count,
                                 (unsigned long long)raw_len);
        }
    }
    const uint64_t n_chunks = raw_len / chunk, rest = raw_len % chunk;
    if (!truncated && rest != 0)
        return seg_error(r, seg, "%llu bytes of raw data are not a whole number of %llu-byte chunks",
                         (unsigned long long)raw_len, (unsigned long long)chunk);
    /* whole chunks, then (a segment cut short by the end of the file) the part of the
     * last chunk that is there */
    uint64_t at = 0;
    for (size_t k = 0; k < r->n_list; k++) {
        tobj *o = &r->obj[r->list[k]];
        if (!o->data_now || !o->has_index || o->count == 0)
            continue;
        const uint64_t sz = o->type == T_STRING ? o->bytes : type_size(o->type);
        int numeric = type_numeric(o->type) && o->depth == 2;
        extent e = { .type = o->type, .swap = (uint8_t)swap, .n_chunks = n_chunks, .chunk_bytes = chunk };
        uint64_t partial = 0, part_off = 0;
        if (o->daqmx) {
            e.off = raw + count0 * o->daq_before + o->daq_offset;
            e.stride = o->daq_width;
            e.per_chunk = o->count;
            if (o->daq_before == 0 && o->daq_width == row) {
                partial = rest / row;
                part_off = raw + n_chunks * chunk + o->daq_offset;
            }
        } else if (interleaved) {
            e.off = raw + at;
            e.stride = (uint32_t)row;
            e.per_chunk = o->count;
            partial = rest >= at + sz ? (rest - at - sz) / row + 1 : 0;
            if (partial > o->count)
                partial = o->count;
            part_off = raw + n_chunks * chunk + at;
            at += sz;
        } else {
            e.off = raw + at;
            e.stride = (uint32_t)sz;
            e.per_chunk = o->count;
            const uint64_t here = o->type == T_STRING ? o->bytes : o->count * sz;
            if (o->type != T_STRING && rest > at)
                partial = (rest - at) / sz < o->count ? (rest - at) / sz : o->count;
            part_off = raw + n_chunks * chunk + at;
            at += here;
        }
        if (!numeric)
            continue;
        int rc = add_extent(o, e);
        if (rc == GB_OK && partial > 0)
            rc = add_extent(o, (extent){ .off = part_off, .per_chunk = partial, .n_chunks = 1,
                                            .chunk_bytes = 0, .stride = e.stride, .type = e.type,
                                            .swap = e.swap });
        if (rc != GB_OK)
            return rc;
    }
    return GB_OK;
}

static int read_exact(int fd, void *buf, size_t n, uint64_t off)
{
    unsigned char *p = buf;
    while (n > 0) {
        ssize_t got = pread(fd, p, n, (off_t)off);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0)
            return -1;
        p += got;
        n -= (size_t)got;
        off += (uint64_t)got;
    }
    return 0;
}

static int walk_segments(tdms_reader *r)
{
    uint64_t pos = 0;
    while (pos < r->size) {
        unsigned char li[LEAD_IN];
        if (r->size - pos < LEAD_IN)
            return seg_error(r, pos, "the lead-in is cut short (%llu of %d bytes)",
                             (unsigned long long)(r->size - pos), LEAD_IN);
        if (read_exact(r->fd, li, LEAD_IN, pos) != 0)
            return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno));
        if (memcmp(li, "TDSm", 4) != 0)
            return seg_error(r, pos, "the lead-in does not start with \"TDSm\"");
        const uint32_t toc = rd32(li + 4, host_big_endian());
        const int swap = ((toc & TOC_BIGENDIAN) != 0) != host_big_endian();
        const uint32_t version = rd32(li + 8, swap);
        const uint64_t next = rd64(li + 12, swap), raw_off = rd64(li + 20, swap);
        if (version != 4712 && version != 4713)
            return seg_error(r, pos, "version %u is not 4712 or 4713", (unsigned)version);
        const uint64_t start = pos + LEAD_IN, avail = r->size - start;
        /* 0xFFFFFFFFFFFFFFFF: LabVIEW stopped while writing (a crash, a power cut) and
         * says so; the segment is read to the file's end, as NI's readers do. A segment
         * that announces an end past the file's end is a file cut short afterwards (a
         * copy, a full disk): the format proves samples are missing, so it is refused. */
        if (next != UINT64_MAX && next > avail)
            return seg_error(r, pos, "the file is truncated: the segment announces %llu bytes "
                             "after its lead-in, the file holds %llu (copy it again)",
                             (unsigned long long)next, (unsigned long long)avail);
        const int truncated = next == UINT64_MAX;
        const uint64_t len = truncated ? avail : next;
        if (raw_off > len)
            return seg_error(r, pos, "the raw data offset %llu points past the segment's end "
                             "(%llu bytes)", (unsigned long long)raw_off, (unsigned long long)len);
        if (toc & TOC_META) {
            if (grow((void **)&r->meta_buf, &r->meta_cap, raw_off ? raw_off : 1, 1) != GB_OK)
                return GB_ENOMEM;
            if (read_exact(r->fd, r->meta_buf, raw_off, start) != 0)
                return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno));
            int rc = parse_meta(r, pos, r->meta_buf, raw_off, swap, toc);
            if (rc != GB_OK)
                return rc;
        }
        if ((toc & TOC_RAW) && len > raw_off) {
            int rc = place_raw(r, pos, start + raw_off, len - raw_off, truncated,
                               (toc & TOC_INTERLEAVED) != 0, swap);
            if (rc != GB_OK)
                return rc;
        }
        if (truncated)
            break;
        pos = start + next;
    }
    return GB_OK;
}

/* ---- scaling (NI_Scale[n]_... properties) ---- */

static int prop_number(const tobj *o, const char *name, double *v)
{
    const prop *p = prop_find(o, name);
    if (p == NULL || !p->is_number)
        return -1;
    *v = p->num;
    return 0;
}

/* The scales of a channel (its own, else its group's, else the file's): the last one
 * applied, fed by its input source (raw data, or another scale), NI's scheme. Linear
 * and polynomial scales are applied; others are refused. */
static int build_scaling(tdms_reader *r, tdms_chan *tc, tobj *ch)
{
    tobj *from[3] = { ch, NULL, NULL };
    for (size_t i = 0; i < r->n_obj; i++) {
        if (r->obj[i].depth == 0)
            from[2] = &r->obj[i];
        else if (r->obj[i].depth == 1 && strcmp(r->obj[i].group, ch->group) == 0)
            from[1] = &r->obj[i];
    }
    for (int level = 0; level < 3; level++) {
        tobj *o = from[level];
        if (o == NULL)
            continue;
        if (o->scale_top == -2) {
            long top = -1;
            for (size_t k = 0; k < o->n_props; k++) {
                unsigned long idx;
                int used = 0;
                if (strncmp(o->props[k].name, "NI_Scale[", 9) == 0 &&
                    sscanf(o->props[k].name, "NI_Scale[%lu]_Scale_Type%n", &idx, &used) == 1 &&
                    o->props[k].name[used] == '\0' && used > 0 && idx < 1000 && (long)idx > top)
                    top = (long)idx;
            }
            o->scale_top = top;
        }
        const long top = o->scale_top;
        if (top < 0)
            continue;
        const prop *st = prop_find(o, "NI_Scaling_Status");
        if (st != NULL && st->str != NULL && strcmp(st->str, "scaled") == 0)
            return GB_OK;
        scale_step chain[16];
        size_t n = 0;
        long idx = top;
        int rc = GB_OK;
        while (idx >= 0 && rc == GB_OK) {
            if (n == 16) {
                rc = gb_error_set(GB_EDATA, "'%s': the scales of channel %s form a chain of more "
                                  "than 16 (or a loop)", r->path, ch->path);
                break;
            }
            char key[96];
            snprintf(key, sizeof key, "NI_Scale[%ld]_Scale_Type", idx);
            const prop *ty = prop_find(o, key);
            /* an input source with no scale of its own is the raw data: DAQmx names
             * its format-changing scaler's index there (npTDMS's raw1.tdms: scale 1,
             * linear, on input 0) */
            if (ty == NULL && n > 0)
                break;
            if (ty == NULL || ty->str == NULL) {
                rc = gb_error_set(GB_EDATA, "'%s': channel %s: scale %ld has no %s", r->path,
                                  ch->path, idx, key);
                break;
            }
            scale_step s = { 0 };
            const char *kind = ty->str;
            if (strcmp(kind, "Linear") == 0) {
                char k1[96], k2[96];
                snprintf(k1, sizeof k1, "NI_Scale[%ld]_Linear_Slope", idx);
                snprintf(k2, sizeof k2, "NI_Scale[%ld]_Linear_Y_Intercept", idx);
                if (prop_number(o, k1, &s.slope) != 0 || prop_number(o, k2, &s.intercept) != 0) {
                    rc = gb_error_set(GB_EDATA, "'%s': channel %s: linear scale %ld lacks its "
                                      "slope or intercept", r->path, ch->path, idx);
                    break;
                }
            } else if (strcmp(kind, "Polynomial") == 0) {
                char k1[96];
                double nc = 4;
                snprintf(k1, sizeof k1, "NI_Scale[%ld]_Polynomial_Coefficients_Size", idx);
                prop_number(o, k1, &nc);
                if (!(nc >= 1 && nc <= 64)) {
                    rc = gb_error_set(GB_EDATA, "'%s': channel %s: polynomial scale %ld has %g "
                                      "coefficients (1 to 64)", r->path, ch->path, idx, nc);
                    break;
                }
                s.poly = 1;
                s.n_coef = (size_t)nc;
                if ((s.coef = calloc(s.n_coef, sizeof *s.coef)) == NULL) {
                    rc = gb_error_set(GB_ENOMEM, "out of memory");
                    break;
                }
                for (size_t q = 0; q < s.n_coef && rc == GB_OK; q++) {
                    snprintf(k1, sizeof k1, "NI_Scale[%ld]_Polynomial_Coefficients[%zu]", idx, q);
                    if (prop_number(o, k1, &s.coef[q]) != 0)
                        rc = gb_error_set(GB_EDATA, "'%s': channel %s: polynomial scale %ld lacks "
                                          "%s", r->path, ch->path, idx, k1);
                }
                if (rc != GB_OK) {
                    free(s.coef);
                    break;
                }
            } else {
                rc = gb_error_set(GB_EDATA, "'%s': channel %s uses an NI scale of type '%s', which "
                                  "gearbench does not apply (linear and polynomial only)", r->path,
                                  ch->path, kind);
                break;
            }
            chain[n++] = s;
            char src[96];
            double in = (double)IDX_NONE;
            snprintf(src, sizeof src, "NI_Scale[%ld]_%s_Input_Source", idx, kind);
            prop_number(o, src, &in);
            idx = in >= 0 && in < (double)idx ? (long)in : -1;
        }
        if (rc == GB_OK && n > 0 && (tc->steps = malloc(n * sizeof *tc->steps)) == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        if (rc != GB_OK) {
            for (size_t q = 0; q < n; q++)
                free(chain[q].coef);
            return rc;
        }
        for (size_t q = 0; q < n; q++)   /* raw first */
            tc->steps[q] = chain[n - 1 - q];
        tc->n_steps = n;
        return GB_OK;
    }
    return GB_OK;
}

static void apply_scaling(const tdms_chan *tc, double *x, size_t n)
{
    for (size_t s = 0; s < tc->n_steps; s++) {
        const scale_step *st = &tc->steps[s];
        if (!st->poly) {
            for (size_t k = 0; k < n; k++)
                x[k] = x[k] * st->slope + st->intercept;
        } else {
            for (size_t k = 0; k < n; k++) {
                double v = st->coef[st->n_coef - 1];
                for (size_t q = st->n_coef - 1; q-- > 0;)
                    v = v * x[k] + st->coef[q];
                x[k] = v;
            }
        }
    }
}

/* ---- reading values ---- */

static int tdms_read(gb_io_reader *base, size_t i, size_t o, double *out, size_t len)
{
    tdms_reader *r = (tdms_reader *)base;
    const tdms_chan *tc = &r->chan[i];
    const tobj *ob = &r->obj[tc->obj];
    double *const out0 = out;
    const size_t len0 = len;
    /* the extent holding o */
    size_t lo = 0, hi = ob->n_ext;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (ob->ext[mid].first <= o)
            lo = mid;
        else
            hi = mid;
    }
    for (size_t k = lo; len > 0; k++) {
        if (k >= ob->n_ext)
            return gb_error_set(GB_EDATA, "'%s': channel '%s' ends early", r->path_copy, tc->name);
        const extent *e = &ob->ext[k];
        const uint64_t j = o - e->first;
        const unsigned sz = type_size(e->type);
        uint64_t c = j / e->per_chunk, v = j % e->per_chunk;
        while (len > 0 && c < e->n_chunks) {
            size_t n = e->per_chunk - v < len ? (size_t)(e->per_chunk - v) : len;
            uint64_t pos = e->off + c * e->chunk_bytes + v * e->stride;
            if (e->stride == sz) {
                /* contiguous: the bytes land in the upper part of out and are widened
                 * in place (value k is read before out[k] is written) */
                unsigned char *dst = (unsigned char *)(out + n) - (size_t)n * sz;
                if (read_exact(r->fd, dst, (size_t)n * sz, pos) != 0)
                    return gb_error_set(GB_EIO, "cannot read channel '%s' of '%s': %s", tc->name,
                                        r->path_copy, errno ? strerror(errno) : "the file is shorter");
                if (!(e->type == T_F64 || e->type == T_F64U) || e->swap)
                    decode(dst, sz, n, e->type, e->swap, out);
            } else {
                size_t done = 0;
                const size_t per_block = (r->scratch_cap - sz) / e->stride + 1;
                while (done < n) {
                    size_t m = n - done < per_block ? n - done : per_block;
                    size_t bytes = (m - 1) * (size_t)e->stride + sz;
                    if (read_exact(r->fd, r->scratch, bytes, pos) != 0)
                        return gb_error_set(GB_EIO, "cannot read channel '%s' of '%s': %s", tc->name,
                                            r->path_copy, errno ? strerror(errno) : "the file is shorter");
                    decode(r->scratch, e->stride, m, e->type, e->swap, out + done);
                    done += m;
                    pos += (uint64_t)m * e->stride;
                }
            }
            out += n;
            o += n;
            len -= n;
            c++;
            v = 0;
        }
    }
    apply_scaling(tc, out0, len0);
    return GB_OK;
}

/* ---- open ---- */

/* 1 / wf_increment, or the exact rate our writer stores beside it; a rate within
 * 1e-13 of a whole number of Hz is that number (wf_increment is 1/rate rounded). */
static int channel_rate(tdms_reader *r, const tobj *o, const char *name, const gb_read_options *opt,
                        double *rate)
{
    const prop *inc = prop_find(o, "wf_increment");
    if (inc == NULL)
        return gb_io_rate_required(opt, r->path, name, rate);
    if (!inc->is_number || !(inc->num > 0.0) || !isfinite(1.0 / inc->num) || 1.0 / inc->num > 1e12)
        return gb_error_set(GB_EDATA, "'%s': channel '%s': wf_increment %g is not a positive "
                            "sample interval", r->path, name, inc->is_number ? inc->num : NAN);
    double fs = 1.0 / inc->num;
    const prop *exact = prop_find(o, "gearbench_sample_rate_hz");
    if (exact != NULL && exact->is_number && exact->num > 0.0 && isfinite(exact->num) &&
        fabs(exact->num - fs) <= 1e-12 * fs) {
        fs = exact->num;
    } else {
        const double whole = nearbyint(fs);
        if (whole > 0.0 && fabs(fs - whole) <= 1e-13 * fs)
            fs = whole;
    }
    *rate = fs;
    return GB_OK;
}

static int is_listed_channel(const tobj *o)
{
    return o->depth == 2 && (o->seen_numeric || o->seen_other);
}

static int build_channels(tdms_reader *r, const gb_read_options *opt)
{
    size_t n_cand = 0;
    for (size_t i = 0; i < r->n_obj; i++)
        if (r->obj[i].depth == 2 && r->obj[i].seen_numeric && !r->obj[i].seen_other)
            n_cand++;
    char **names = calloc(n_cand ? n_cand : 1, sizeof *names);
    size_t *objs = calloc(n_cand ? n_cand : 1, sizeof *objs);
    int rc = names && objs ? GB_OK : gb_error_set(GB_ENOMEM, "out of memory");
    size_t m = 0;
    for (size_t i = 0; rc == GB_OK && i < r->n_obj; i++) {
        const tobj *o = &r->obj[i];
        if (!is_listed_channel(o))
            continue;
        if (o->seen_numeric && o->seen_other) {
            rc = gb_error_set(GB_EDATA, "'%s': channel %s holds numbers in one segment and %s in "
                              "another", r->path, o->path, type_name(o->other_type));
            break;
        }
        if (!o->seen_numeric)
            continue;
        objs[m++] = i;
    }
    /* names: the channel's own when no other channel has it, else "group:channel" (not
     * '/': an HDF5 dataset name cannot hold it, and every format converts to HDF5) */
    for (size_t a = 0; rc == GB_OK && a < m; a++) {
        const tobj *o = &r->obj[objs[a]];
        int dup = o->name[0] == '\0';
        for (size_t b = 0; !dup && b < m; b++)
            dup = b != a && strcmp(r->obj[objs[b]].name, o->name) == 0;
        size_t need = strlen(o->group) + strlen(o->name) + 2;
        if ((names[a] = malloc(need)) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            break;
        }
        if (dup)
            snprintf(names[a], need, "%s:%s", o->group, o->name);
        else
            snprintf(names[a], need, "%s", o->name);
    }
    for (size_t a = 0; rc == GB_OK && a < m; a++)
        for (size_t b = a + 1; rc == GB_OK && b < m; b++)
            if (strcmp(names[a], names[b]) == 0)
                rc = gb_error_set(GB_EDATA, "'%s': two channels are both called '%s'", r->path, names[a]);
    /* a request for a channel gearbench skips gets the reason */
    for (size_t k = 0; rc == GB_OK && opt != NULL && opt->channels != NULL && k < opt->n_channels; k++) {
        const char *want = opt->channels[k];
        int found = 0;
        for (size_t a = 0; a < m && !found; a++)
            found = strcmp(names[a], want) == 0;
        for (size_t i = 0; !found && rc == GB_OK && i < r->n_obj; i++) {
            const tobj *o = &r->obj[i];
            if (o->depth == 2 && !o->seen_numeric && o->seen_other && strcmp(o->name, want) == 0)
                rc = gb_error_set(GB_EDATA, "'%s': channel '%s' holds %s, which gearbench does "
                                  "not read as samples", r->path, want, type_name(o->other_type));
        }
    }
    if (rc == GB_OK)
        rc = gb_io_selection_missing(opt, r->path, (const char *const *)names, m);
    size_t n = 0;
    if (rc == GB_OK) {
        r->chan = calloc(m ? m : 1, sizeof *r->chan);
        r->base.ch = calloc(m ? m : 1, sizeof *r->base.ch);
        if (r->chan == NULL || r->base.ch == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t a = 0; rc == GB_OK && a < m; a++) {
        if (!gb_io_selected(opt, names[a]))
            continue;
        const tobj *o = &r->obj[objs[a]];
        tdms_chan *tc = &r->chan[n];
        gb_channel *ch = &r->base.ch[n];
        tc->obj = objs[a];
        tc->name = names[a];
        names[a] = NULL;
        r->base.n = ++n;
        double rate;
        if ((rc = channel_rate(r, o, tc->name, opt, &rate)) != GB_OK)
            break;
        const prop *u = prop_find(o, "unit_string");
        if ((tc->unit = strdup(u != NULL && u->str != NULL ? u->str : "")) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            break;
        }
        int ppr = 0;
        const prop *pp = prop_find(o, "ppr");
        if (pp != NULL) {
            if (!pp->is_number || pp->num < 0 || pp->num > 1e6 || pp->num != floor(pp->num)) {
                rc = gb_error_set(GB_EDATA, "'%s': channel '%s': ppr %g is not a whole number of "
                                  "pulses in [0, 1e6]", r->path, tc->name, pp->is_number ? pp->num : NAN);
                break;
            }
            ppr = (int)pp->num;
        }
        if (o->total > SIZE_MAX / sizeof(double)) {
            rc = gb_error_set(GB_EDATA, "'%s': channel '%s' claims %llu samples", r->path, tc->name,
                              (unsigned long long)o->total);
            break;
        }
        if ((rc = build_scaling(r, tc, &r->obj[objs[a]])) != GB_OK)
            break;
        *ch = (gb_channel){ .name = tc->name, .unit = tc->unit, .sample_rate = rate, .ppr = ppr,
                            .length = (size_t)o->total, .data = NULL };
    }
    for (size_t a = 0; names != NULL && a < m; a++)
        free(names[a]);
    free(names);
    free(objs);
    return rc;
}

/* Extended-precision channels are refused by name when selected; timestamps,
 * strings and complex channels are left out (docs/io.md). */
static int check_extended(tdms_reader *r, const gb_read_options *opt)
{
    for (size_t i = 0; i < r->n_obj; i++) {
        const tobj *o = &r->obj[i];
        if (o->depth != 2 || !o->seen_other || (o->other_type != T_EXT && o->other_type != T_EXTU))
            continue;
        if (opt != NULL && opt->channels != NULL && !gb_io_selected(opt, o->name))
            continue;
        return gb_error_set(GB_EDATA, "'%s': channel %s holds extended-precision (80-bit) floats, "
                            "which gearbench does not read; store it as double", r->path, o->path);
    }
    return GB_OK;
}

static int tdms_meta(gb_io_reader *base, gb_recording *rec)
{
    tdms_reader *r = (tdms_reader *)base;
    int rc = GB_OK;
    size_t total = 0;
    for (size_t i = 0; i < r->n_obj; i++)
        if (r->obj[i].depth <= 1)
            total += r->obj[i].n_props;
    if (total > MAX_META)
        return gb_error_set(GB_EDATA, "'%s': %zu file and group properties (gearbench keeps at most "
                            "%d as metadata)", r->path_copy, total, MAX_META);
    for (size_t i = 0; rc == GB_OK && i < r->n_obj; i++) {
        const tobj *o = &r->obj[i];
        if (o->depth > 1)
            continue;
        for (size_t k = 0; rc == GB_OK && k < o->n_props; k++) {
            const prop *p = &o->props[k];
            char key[512];
            if (o->depth == 0)
                snprintf(key, sizeof key, "%s", p->name);
            else
                snprintf(key, sizeof key, "%s:%s", o->group, p->name);
            if (key[0] == '\0' || (o->depth == 0 && (strcmp(key, SUM_DIRECTIVE) == 0 ||
                                                      strcmp(key, SUM_TRAILER_NAME) == 0)))
                continue;   /* the checksum's, not the recording's */
            rc = p->is_number ? gb_recording_set_meta_number(rec, key, p->num)
                              : gb_recording_set_meta_string(rec, key, p->str);
        }
    }
    /* per channel: a start offset that is not 0 and the start time */
    for (size_t i = 0; rc == GB_OK && i < r->base.n; i++) {
        const tobj *o = &r->obj[r->chan[i].obj];
        const prop *p = prop_find(o, "wf_start_offset");
        char key[512];
        if (p != NULL && p->is_number && p->num != 0.0) {
            snprintf(key, sizeof key, "%s:wf_start_offset", r->chan[i].name);
            rc = gb_recording_set_meta_number(rec, key, p->num);
        }
        p = prop_find(o, "wf_start_time");
        if (rc == GB_OK && p != NULL && p->str != NULL) {
            snprintf(key, sizeof key, "%s:wf_start_time", r->chan[i].name);
            rc = gb_recording_set_meta_string(rec, key, p->str);
        }
    }
    if (rc != GB_OK)
        gb_error_prefix("'%s': ", r->path_copy);
    return rc;
}

static const gb_io_reader_ops tdms_ops = { .close = tdms_close, .read = tdms_read, .meta = tdms_meta };

static void sum_trailer(unsigned char out[SUM_TRAILER], uint32_t crc);

/* A file we wrote ends with its checksum segment: every byte before it verified here,
 * before anything is parsed. A file whose first segment has the directive and no such
 * last segment was cut or damaged; a file with neither (others') is read as it is. */
static int sum_check(tdms_reader *r)
{
    unsigned char t[SUM_TRAILER], want[SUM_TRAILER];
    sum_trailer(want, 0);
    if (r->size >= LEAD_IN + SUM_TRAILER) {
        if (read_exact(r->fd, t, SUM_TRAILER, r->size - SUM_TRAILER) != 0)
            return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno));
        if (memcmp(t, want, SUM_TRAILER - 8) == 0)
            return gb_io_crc32_verify(r->fd, 0, (off_t)(r->size - SUM_TRAILER), (const char *)t + SUM_TRAILER - 8,
                                      r->path, "last segment");
    }
    /* the directive: the file object first, its first property (the writer's layout) */
    static const unsigned char d1[] = { 1, 0, 0, 0, '/', 0xff, 0xff, 0xff, 0xff };
    static const unsigned char d2[] = { sizeof SUM_DIRECTIVE - 1, 0, 0, 0 };
    unsigned char h[LEAD_IN + 4 + sizeof d1 + 4 + sizeof d2 + sizeof SUM_DIRECTIVE - 1];
    if (r->size < sizeof h || read_exact(r->fd, h, sizeof h, 0) != 0)
        return GB_OK;
    const unsigned char *q = h + LEAD_IN + 4;
    if (memcmp(q, d1, sizeof d1) == 0 && memcmp(q + sizeof d1 + 4, d2, sizeof d2) == 0 &&
        memcmp(q + sizeof d1 + 4 + sizeof d2, SUM_DIRECTIVE, sizeof SUM_DIRECTIVE - 1) == 0)
        return gb_error_set(GB_EDATA, "'%s': its checksum segment is missing (its first segment "
                            "says one ends the file): the file is truncated or corrupt", r->path);
    return GB_OK;
}

static int probe_tdms(const gb_io_probe *p)
{
    return p->n >= 4 && (memcmp(p->head, "TDSm", 4) == 0 || memcmp(p->head, "TDSh", 4) == 0);
}

static gb_io_reader *open_tdms(const char *path, off_t size, const gb_read_options *opt)
{
    unsigned char tag[4] = { 0 };
    tdms_reader *r = calloc(1, sizeof *r);
    if (r == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    r->base.ops = &tdms_ops;
    r->path = path;
    r->size = (uint64_t)size;
    r->fd = open(path, O_RDONLY | O_CLOEXEC);
    int rc = GB_OK;
    if (r->fd < 0)
        rc = gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    else if (size < 4 || read_exact(r->fd, tag, 4, 0) != 0 ||
             (memcmp(tag, "TDSm", 4) != 0 && memcmp(tag, "TDSh", 4) != 0))
        rc = gb_error_set(GB_ENOINPUT, "cannot read '%s': not an NI TDMS file (no \"TDSm\" tag)", path);
    else if (memcmp(tag, "TDSh", 4) == 0)
        rc = gb_error_set(GB_ENOINPUT, "cannot read '%s': it is a TDMS index file (.tdms_index); "
                          "open the .tdms file it indexes", path);
    if (rc == GB_OK) {
        r->scratch_cap = SCRATCH_BYTES;
        if ((r->scratch = malloc(r->scratch_cap)) == NULL || (r->path_copy = strdup(path)) == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    if (rc == GB_OK)
        rc = sum_check(r);
    if (rc == GB_OK)
        rc = walk_segments(r);
    if (rc == GB_OK)
        rc = check_extended(r, opt);
    if (rc == GB_OK)
        rc = build_channels(r, opt);
    free(r->meta_buf);
    r->meta_buf = NULL;
    if (rc != GB_OK) {
        tdms_close(&r->base);
        return NULL;
    }
    r->path = r->path_copy;
    return &r->base;
}

/* ---- the writer: group "gearbench", double data ---- */

static void put_str(gb_io_bytes *b, const char *s)
{
    const size_t n = strlen(s);
    if (n > UINT32_MAX) {
        b->failed = 1;
        return;
    }
    gb_io_bytes_u32(b, (uint32_t)n);
    gb_io_bytes_put(b, s, n);
}

static void put_f64(gb_io_bytes *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    gb_io_bytes_u64(b, u);
}

static void put_prop_f64(gb_io_bytes *b, const char *name, double v)
{
    put_str(b, name);
    gb_io_bytes_u32(b, T_F64);
    put_f64(b, v);
}

static void put_prop_str(gb_io_bytes *b, const char *name, const char *v)
{
    put_str(b, name);
    gb_io_bytes_u32(b, T_STRING);
    put_str(b, v);
}

/* "'name'" with every quote doubled. */
static void put_path_part(gb_io_bytes *b, const char *s)
{
    gb_io_bytes_put(b, "'", 1);
    for (; *s; s++)
        gb_io_bytes_put(b, *s == '\'' ? "''" : s, *s == '\'' ? 2 : 1);
    gb_io_bytes_put(b, "'", 1);
}

static void put_path(gb_io_bytes *b, const char *group, const char *name)
{
    gb_io_bytes p = { 0 };
    gb_io_bytes_put(&p, "/", 1);
    put_path_part(&p, group);
    if (name != NULL) {
        gb_io_bytes_put(&p, "/", 1);
        put_path_part(&p, name);
    }
    if (p.failed) {
        b->failed = 1;
    } else {
        gb_io_bytes_u32(b, (uint32_t)p.n);
        gb_io_bytes_put(b, p.p, p.n);
    }
    free(p.p);
}

/* The last segment of a file we write (docs/io.md "NI TDMS", checksum): metadata only, the
 * file object's property gearbench_crc32, 8 hex digits, the CRC-32 of every byte before
 * the segment. Fixed bytes, so that the reader finds it without parsing. */
static void sum_trailer(unsigned char out[SUM_TRAILER], uint32_t crc)
{
    gb_io_bytes b = { .p = out, .cap = SUM_TRAILER };
    gb_io_bytes_put(&b, "TDSm", 4);
    gb_io_bytes_u32(&b, TOC_META);
    gb_io_bytes_u32(&b, 4713);
    gb_io_bytes_u64(&b, SUM_TRAILER - LEAD_IN);
    gb_io_bytes_u64(&b, SUM_TRAILER - LEAD_IN);
    gb_io_bytes_u32(&b, 1);
    put_str(&b, "/");
    gb_io_bytes_u32(&b, IDX_NONE);
    gb_io_bytes_u32(&b, 1);
    char hex[9] = { 0 };
    gb_io_put_hex32(hex, crc);
    put_prop_str(&b, SUM_TRAILER_NAME, hex);
}

/* The streamed writer (gb_io_tdms_columns, column_writer.h; docs/io.md "NI TDMS"): a first
 * segment of metadata only (the file object's checksum directive, the group, every channel
 * with its properties), then a segment per block of one channel (its raw index and TDMS_BLOCK
 * doubles, or a whole channel handed over at once), then the recording's metadata as file
 * properties, then the checksum segment. What it holds: a block per channel. */
enum { TDMS_BLOCK = 1 << 16 };

typedef struct tdms_out {
    char *path;
    const gb_channel *ch;
    size_t n;
    gb_atomic_file *af;
    FILE *fp;
    uint32_t crc;          /* of every byte written */
    double **buf;          /* [n]: TDMS_BLOCK samples each, allocated at the first use */
    size_t *held;
} tdms_out;

static void out_free(tdms_out *o)
{
    for (size_t i = 0; o->buf != NULL && i < o->n; i++)
        free(o->buf[i]);
    free(o->buf);
    free(o->held);
    free(o->path);
    free(o);
}

static int out_bytes(tdms_out *o, const void *p, size_t n)
{
    if (n > 0 && fwrite(p, 1, n, o->fp) != n)
        return gb_error_set(GB_EIO, "cannot write '%s': %s", o->path, strerror(errno));
    o->crc = gb_io_crc32(o->crc, p, n);
    return GB_OK;
}

/* a segment: its lead-in (toc), its metadata m, then raw bytes of doubles x[k] */
static int out_segment(tdms_out *o, uint32_t toc, gb_io_bytes *m, const double *x, size_t k)
{
    if (m->failed)
        return gb_error_set(GB_ENOMEM, "out of memory writing '%s'", o->path);
    unsigned char li[LEAD_IN];
    gb_io_bytes l = { .p = li, .cap = sizeof li };
    gb_io_bytes_put(&l, "TDSm", 4);
    gb_io_bytes_u32(&l, toc | (k > 0 ? TOC_RAW : 0));
    gb_io_bytes_u32(&l, 4713);
    gb_io_bytes_u64(&l, (uint64_t)m->n + (uint64_t)k * 8);
    gb_io_bytes_u64(&l, (uint64_t)m->n);
    int rc = out_bytes(o, li, sizeof li);
    if (rc == GB_OK)
        rc = out_bytes(o, m->p, m->n);
    if (rc == GB_OK && !host_big_endian())
        rc = out_bytes(o, x, k * sizeof *x);
    uint64_t blk[1024];
    for (size_t at = 0; rc == GB_OK && host_big_endian() && at < k; at += 1024) {
        size_t q = k - at < 1024 ? k - at : 1024;
        for (size_t j = 0; j < q; j++) {
            memcpy(&blk[j], &x[at + j], 8);
            blk[j] = __builtin_bswap64(blk[j]);
        }
        rc = out_bytes(o, blk, q * 8);
    }
    return rc;
}

static void put_raw_index(gb_io_bytes *m, uint64_t count)
{
    gb_io_bytes_u32(m, 20);
    gb_io_bytes_u32(m, T_F64);
    gb_io_bytes_u32(m, 1);
    gb_io_bytes_u64(m, count);
}

/* channel i's k samples x as one segment */
static int out_data(tdms_out *o, size_t i, const double *x, size_t k)
{
    gb_io_bytes m = { 0 };
    gb_io_bytes_u32(&m, 1);
    put_path(&m, "gearbench", o->ch[i].name);
    put_raw_index(&m, k);
    gb_io_bytes_u32(&m, 0);
    int rc = out_segment(o, TOC_META | TOC_NEWOBJ, &m, x, k);
    free(m.p);
    return rc;
}

static int tdms_cols_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                           size_t n)
{
    (void)opt;
    if (n == 0)
        return gb_error_set(GB_EINVAL, "cannot write '%s': the recording has no channels", path);
    for (size_t i = 0; i < n; i++)
        if (!(ch[i].sample_rate > 0.0) || !isfinite(ch[i].sample_rate))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has sample rate %g Hz",
                                path, ch[i].name, ch[i].sample_rate);
    tdms_out *o = calloc(1, sizeof *o);
    if (o == NULL || (o->path = strdup(path)) == NULL || (o->buf = calloc(n, sizeof *o->buf)) == NULL ||
        (o->held = calloc(n, sizeof *o->held)) == NULL) {
        if (o != NULL)
            out_free(o);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    o->ch = ch;
    o->n = n;
    gb_io_bytes m = { 0 };
    gb_io_bytes_u32(&m, (uint32_t)(n + 2));
    /* the file object: the checksum's directive (the recording's metadata comes last) */
    put_str(&m, "/");
    gb_io_bytes_u32(&m, IDX_NONE);
    gb_io_bytes_u32(&m, 1);
    put_prop_str(&m, SUM_DIRECTIVE, SUM_DIRECTIVE_VALUE);
    put_path(&m, "gearbench", NULL);
    gb_io_bytes_u32(&m, IDX_NONE);
    gb_io_bytes_u32(&m, 0);
    for (size_t i = 0; i < n; i++) {
        const gb_channel *c = &ch[i];
        put_path(&m, "gearbench", c->name);
        put_raw_index(&m, 0);   /* the type; the samples follow in later segments */
        gb_io_bytes_u32(&m, 5);
        put_prop_f64(&m, "wf_increment", 1.0 / c->sample_rate);
        put_prop_f64(&m, "wf_start_offset", 0.0);
        put_prop_str(&m, "unit_string", c->unit != NULL ? c->unit : "");
        put_str(&m, "ppr");
        gb_io_bytes_u32(&m, T_I32);
        gb_io_bytes_u32(&m, (uint32_t)c->ppr);
        put_prop_f64(&m, "gearbench_sample_rate_hz", c->sample_rate);
    }
    int rc = GB_OK;
    if ((o->af = gb_atomic_open(path)) == NULL)
        rc = gb_error_code();
    else
        o->fp = gb_atomic_stream(o->af);
    if (rc == GB_OK)
        rc = out_segment(o, TOC_META | TOC_NEWOBJ, &m, NULL, 0);
    free(m.p);
    if (rc != GB_OK) {
        gb_atomic_abort(o->af);
        out_free(o);
        return rc;
    }
    *ctx = o;
    return GB_OK;
}

static int tdms_cols_append(void *ctx, size_t i, const double *x, size_t n)
{
    tdms_out *o = ctx;
    while (n > 0) {
        if (o->held[i] == 0 && n >= TDMS_BLOCK)
            return out_data(o, i, x, n);   /* handed over whole: one segment */
        if (o->buf[i] == NULL && (o->buf[i] = malloc(TDMS_BLOCK * sizeof **o->buf)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        size_t take = TDMS_BLOCK - o->held[i] < n ? TDMS_BLOCK - o->held[i] : n;
        memcpy(o->buf[i] + o->held[i], x, take * sizeof *x);
        o->held[i] += take;
        x += take;
        n -= take;
        if (o->held[i] == TDMS_BLOCK) {
            int rc = out_data(o, i, o->buf[i], TDMS_BLOCK);
            o->held[i] = 0;
            if (rc != GB_OK)
                return rc;
        }
    }
    return GB_OK;
}

static void tdms_cols_abort(void *ctx)
{
    tdms_out *o = ctx;
    if (o == NULL)
        return;
    gb_atomic_abort(o->af);
    out_free(o);
}

static int tdms_cols_finish(void *ctx, const gb_recording *rec)
{
    tdms_out *o = ctx;
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < o->n; i++)
        if (o->held[i] > 0)
            rc = out_data(o, i, o->buf[i], o->held[i]);
    const size_t n_meta = rec != NULL ? gb_recording_meta_count(rec) : 0;
    if (rc == GB_OK && n_meta > 0) {
        gb_io_bytes m = { 0 };
        gb_io_bytes_u32(&m, 1);
        put_str(&m, "/");
        gb_io_bytes_u32(&m, IDX_NONE);
        gb_io_bytes_u32(&m, (uint32_t)n_meta);
        for (size_t k = 0; k < n_meta; k++) {
            int is_number = 0;
            const char *key = gb_recording_meta_key(rec, k, &is_number);
            if (is_number) {
                double v = 0.0;
                gb_recording_get_meta_number(rec, key, &v);
                put_prop_f64(&m, key, v);
            } else {
                const char *v = "";
                gb_recording_get_meta_string(rec, key, &v);
                put_prop_str(&m, key, v);
            }
        }
        rc = out_segment(o, TOC_META | TOC_NEWOBJ, &m, NULL, 0);
        free(m.p);
    }
    unsigned char trailer[SUM_TRAILER];
    sum_trailer(trailer, o->crc);
    if (rc == GB_OK && fwrite(trailer, 1, sizeof trailer, o->fp) != sizeof trailer)
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", o->path, strerror(errno));
    if (rc != GB_OK) {
        tdms_cols_abort(o);
        return rc;
    }
    rc = gb_atomic_commit(o->af);
    out_free(o);
    return rc;
}

const gb_io_column_format gb_io_tdms_columns = {
    .begin = tdms_cols_begin,
    .append = tdms_cols_append,
    .finish = tdms_cols_finish,
    .abort = tdms_cols_abort,
};

static int write_tdms(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    return gb_io_columns_write(&gb_io_tdms_columns, rec, path, opt);
}

static const char *const tdms_extensions[] = { ".tdms", NULL };

const gb_io_driver gb_io_driver_tdms = {
    .name = "tdms",
    .format = GB_FORMAT_TDMS,
    .what = "NI TDMS",
    .probe = probe_tdms,
    .open = open_tdms,
    .write = write_tdms,
    .extensions = tdms_extensions,
};
