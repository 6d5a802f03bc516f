/* The native recording format, HDF5 `gearbench-recording` version 1 (docs/io.md):
 * root attributes format/version, /channels with one 1-D float dataset per channel
 * (sample_rate, unit, ppr attributes), optional /meta attributes. Each channel lands
 * straight in its double buffer: the layout this writer produces (float32 or float64
 * LE chunks, shuffled and deflated) chunk by chunk through libdeflate, anything else
 * by one H5Dread (float32 into the buffer's upper half, then widened in place). Writes
 * (gb_io_hdf5_fapl_create, gb_io_hdf5_dcpl_create) use the v1.10 file format, whose
 * metadata is checksummed, fixed-length strings, and chunks shuffled, deflated and
 * then Fletcher-32 checksummed, which the direct path verifies itself (fletcher32.c):
 * a flipped bit in a file we wrote is refused, not read.
 * Every HDF5 call runs under one static mutex: HDF5 1.10 is not thread-safe on every
 * build, and its error stack is global state. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "recording_internal.h"
#include "hdf5_pieces.h"
#include "driver.h"
#include "fletcher32.h"
#include "common/big_alloc.h"
#include "common/threads.h"

#include <hdf5.h>
#include <libdeflate.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static pthread_mutex_t hdf5_mutex = PTHREAD_MUTEX_INITIALIZER;

/* Set (under the lock) when a failed HDF5 call's error stack named a checksum: HDF5
 * clears its stack at the next call, so the failure is noted as it happens. */
static int h5_checksum_failed;

static herr_t checksum_walk(unsigned n, const H5E_error2_t *err, void *data)
{
    (void)n;
    (void)data;
    if (err->desc != NULL && (strstr(err->desc, "checksum") != NULL || strstr(err->desc, "Fletcher32") != NULL))
        h5_checksum_failed = 1;
    return 0;
}

/* HDF5's "automatic" error handler, called as a failing API call returns: notes a
 * checksum failure and prints nothing. */
static herr_t note_checksum(hid_t estack, void *data)
{
    (void)data;
    H5Ewalk2(estack, H5E_WALK_UPWARD, checksum_walk, NULL);
    return 0;
}

void gb_io_hdf5_lock(void)
{
    pthread_mutex_lock(&hdf5_mutex);
    /* Before HDF5's first call: no library shutdown at exit. HDF5 1.10 loops and then
     * crashes in that shutdown when a file failed to close (a write refused by a full
     * disk, left as a dangling id), which turned a clean exit 74 into a signal; every
     * file we open is closed explicitly, so the shutdown has nothing to do for us. */
    static int atexit_off;
    if (!atexit_off) {
        H5dont_atexit();
        atexit_off = 1;
    }
    /* Per thread on thread-safe builds, global otherwise: set it every time. The
     * library never prints, and HDF5 would print its whole error stack. */
    H5Eset_auto2(H5E_DEFAULT, note_checksum, NULL);
    h5_checksum_failed = 0;
}

/* rc, with ": checksum mismatch in its metadata: the file is corrupt" added to a GB_EDATA
 * message when HDF5 refused the file for a checksum (of the v1.10 format's metadata)
 * since the lock was taken, so that every such refusal says so, whichever of our
 * calls met it. Call under the lock. */
static int h5_say_checksum(int rc)
{
    if (rc != GB_EDATA || !h5_checksum_failed || strstr(gb_error_message(), "checksum mismatch") != NULL)
        return rc;
    char msg[1024];
    snprintf(msg, sizeof msg, "%s", gb_error_message());
    return gb_error_set(GB_EDATA, "%s: checksum mismatch in its metadata: the file is corrupt", msg);
}

void gb_io_hdf5_unlock(void)
{
    pthread_mutex_unlock(&hdf5_mutex);
}

/* Deflate cannot compress better than about 1032:1; allow a little more for the
 * shuffle filter's headers. Bounds what a chunked dataset may claim to hold. */
enum { MAX_COMPRESSION_RATIO = 1100 };
/* 64 Ki samples per chunk: 256 KiB as float32, inside HDF5's 1 MiB chunk cache. */
enum { CHUNK_SAMPLES = 65536 };

static const char FORMAT_NAME[] = "gearbench-recording";

/* What a channel's attributes may say (docs/io.md "HDF5 layout"): a sample rate
 * from one sample per 11.6 days to 1 GHz, a tach of 1 to 10^6 pulses per revolution
 * (encoders of 2^16 lines interpolated 16 times fit), a unit of at most 64 bytes. */
#define RATE_MIN_HZ 1e-6
#define RATE_MAX_HZ 1e9
enum { PPR_MAX = 1000000, UNIT_MAX = 64, NAME_MAX_BYTES = 4096 };

/* s is UTF-8 without control characters (C0, DEL, C1) and without overlong forms or
 * surrogates: a name or unit fit to print in a table. */
static int printable_utf8(const char *s)
{
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        unsigned c = *p, n, cp;
        if (c < 0x20 || c == 0x7f)
            return 0;
        if (c < 0x80) {
            p++;
            continue;
        }
        if (c >= 0xc2 && c <= 0xdf) { n = 1; cp = c & 0x1f; }
        else if (c >= 0xe0 && c <= 0xef) { n = 2; cp = c & 0x0f; }
        else if (c >= 0xf0 && c <= 0xf4) { n = 3; cp = c & 0x07; }
        else return 0;
        for (unsigned i = 1; i <= n; i++) {
            if ((p[i] & 0xc0) != 0x80)
                return 0;
            cp = cp << 6 | (p[i] & 0x3f);
        }
        if ((n == 2 && cp < 0x800) || (n == 3 && (cp < 0x10000 || cp > 0x10ffff)) ||
            (cp >= 0xd800 && cp <= 0xdfff) || (cp >= 0x80 && cp < 0xa0))
            return 0;
        p += n + 1;
    }
    return 1;
}

/* ---- error text from the HDF5 stack ---- */

typedef struct h5_msg {
    char text[256];
    int fletcher;      /* some message on the stack is the Fletcher-32 filter's */
    int write_failed;  /* some entry is a refused write (H5E_WRITEERROR): an I/O error */
} h5_msg;

static herr_t walk_cb(unsigned n, const H5E_error2_t *err, void *data)
{
    h5_msg *m = data;
    if (n == 0 && err->desc != NULL)
        snprintf(m->text, sizeof m->text, "%s", err->desc);
    if (err->desc != NULL && strstr(err->desc, "Fletcher32") != NULL)
        m->fletcher = 1;
    if (err->min_num == H5E_WRITEERROR)
        m->write_failed = 1;
    return 0;
}

/* The innermost HDF5 message ("truncated file: eof = ..."), or "" when none. */
static const char *h5_last_error(h5_msg *m)
{
    m->text[0] = '\0';
    m->fletcher = 0;
    m->write_failed = 0;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk_cb, m);
    return m->text;
}

/* (hdf5_pieces.h) */
const char *gb_io_hdf5_last_error(char *buf, size_t n, int *write_failed)
{
    h5_msg m;
    h5_last_error(&m);
    snprintf(buf, n, "%s", m.text);
    if (write_failed != NULL)
        *write_failed = m.write_failed;
    return buf;
}

/* ---- reading attributes ---- */

/* A scalar or one-element attribute. */
static int attr_is_single(hid_t attr)
{
    hid_t space = H5Aget_space(attr);
    if (space < 0)
        return 0;
    H5S_class_t cls = H5Sget_simple_extent_type(space);
    hssize_t npoints = H5Sget_simple_extent_npoints(space);
    H5Sclose(space);
    return cls == H5S_SCALAR || (cls == H5S_SIMPLE && npoints == 1);
}

/* Read a numeric (integer or float) single attribute as double. GB_EDATA on a
 * non-numeric or array attribute; `what` names it for the message. */
static int attr_read_double(hid_t attr, double *value, int *is_integer, const char *what,
                            const char *path)
{
    hid_t type = H5Aget_type(attr);
    H5T_class_t cls = type >= 0 ? H5Tget_class(type) : H5T_NO_CLASS;
    if (type >= 0)
        H5Tclose(type);
    if ((cls != H5T_INTEGER && cls != H5T_FLOAT) || !attr_is_single(attr))
        return gb_error_set(GB_EDATA, "'%s': %s is not a single number", path, what);
    if (cls == H5T_INTEGER) {
        long long v;
        if (H5Aread(attr, H5T_NATIVE_LLONG, &v) < 0)
            return gb_error_set(GB_EDATA, "'%s': cannot read %s", path, what);
        *value = (double)v;
    } else if (H5Aread(attr, H5T_NATIVE_DOUBLE, value) < 0) {
        return gb_error_set(GB_EDATA, "'%s': cannot read %s", path, what);
    }
    if (is_integer != NULL)
        *is_integer = cls == H5T_INTEGER;
    return GB_OK;
}

/* Read a single string attribute, fixed- or variable-length, into a malloc'd copy
 * (trailing blanks of space-padded strings removed). */
static int attr_read_string(hid_t attr, char **out, const char *what, const char *path)
{
    *out = NULL;
    hid_t type = H5Aget_type(attr);
    if (type < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot read %s", path, what);
    int rc = GB_OK;
    if (H5Tget_class(type) != H5T_STRING || !attr_is_single(attr)) {
        rc = gb_error_set(GB_EDATA, "'%s': %s is not a single string", path, what);
    } else if (H5Tis_variable_str(type) > 0) {
        hid_t mem = H5Tcopy(H5T_C_S1);
        char *s = NULL;
        H5Tset_size(mem, H5T_VARIABLE);
        H5Tset_cset(mem, H5Tget_cset(type));
        if (H5Aread(attr, mem, &s) < 0) {
            rc = gb_error_set(GB_EDATA, "'%s': cannot read %s", path, what);
        } else {
            *out = strdup(s ? s : "");
            if (*out == NULL)
                rc = gb_error_set(GB_ENOMEM, "out of memory");
        }
        if (s != NULL)
            H5free_memory(s);
        H5Tclose(mem);
    } else {
        size_t size = H5Tget_size(type);
        if (size == 0 || size > (1u << 24)) {
            rc = gb_error_set(GB_EDATA, "'%s': %s has an implausible size (%zu bytes)", path, what, size);
        } else {
            hid_t mem = H5Tcopy(H5T_C_S1);
            H5Tset_size(mem, size + 1);
            H5Tset_strpad(mem, H5T_STR_NULLTERM);
            H5Tset_cset(mem, H5Tget_cset(type));
            char *s = calloc(size + 1, 1);
            if (s == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
            } else if (H5Aread(attr, mem, s) < 0) {
                rc = gb_error_set(GB_EDATA, "'%s': cannot read %s", path, what);
                free(s);
            } else {
                s[size] = '\0';
                size_t len = strlen(s);
                while (len > 0 && s[len - 1] == ' ')
                    s[--len] = '\0';
                *out = s;
            }
            H5Tclose(mem);
        }
    }
    H5Tclose(type);
    return rc;
}

/* Open attribute `name` of `obj` if present: *attr < 0 when absent. */
static int attr_open(hid_t obj, const char *name, hid_t *attr, const char *path)
{
    *attr = -1;
    htri_t exists = H5Aexists(obj, name);
    if (exists < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot read attribute '%s'", path, name);
    if (exists == 0)
        return GB_OK;
    *attr = H5Aopen(obj, name, H5P_DEFAULT);
    if (*attr < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot open attribute '%s'", path, name);
    return GB_OK;
}

/* ---- reading ---- */

typedef struct reader {
    const char *path;
    off_t file_size;
    hid_t file, channels;
    char **names;        /* every dataset name under /channels, in storage order */
    size_t n_names;
    H5_index_t order;    /* creation order when the writer tracked it, else by name */
    /* the direct chunk path's buffer of stored (deflated) bytes, for every channel */
    unsigned char *raw;
    size_t raw_cap;
    struct libdeflate_decompressor *inflater;
} reader;

static int check_root(reader *r)
{
    hid_t attr;
    int rc = attr_open(r->file, "format", &attr, r->path);
    if (rc != GB_OK)
        return rc;
    if (attr < 0)
        return gb_error_set(GB_EDATA, "'%s' is HDF5 but not a gearbench-recording "
                            "(no 'format' attribute on the root group)", r->path);
    char *format = NULL;
    rc = attr_read_string(attr, &format, "the 'format' attribute", r->path);
    H5Aclose(attr);
    if (rc == GB_OK && strcmp(format, FORMAT_NAME) != 0)
        rc = gb_error_set(GB_EDATA, "'%s' is HDF5 but not a gearbench-recording (format '%.64s')",
                          r->path, format);
    free(format);
    if (rc != GB_OK)
        return rc;

    if ((rc = attr_open(r->file, "version", &attr, r->path)) != GB_OK)
        return rc;
    if (attr < 0)
        return gb_error_set(GB_EDATA, "'%s': gearbench-recording without a 'version' attribute", r->path);
    double version;
    int is_int;
    rc = attr_read_double(attr, &version, &is_int, "the 'version' attribute", r->path);
    H5Aclose(attr);
    if (rc == GB_OK && version != 1.0)
        rc = gb_error_set(GB_EDATA, "'%s': gearbench-recording version %g is not supported "
                          "(this reader knows version 1)", r->path, version);
    return rc;
}

static int list_channels(reader *r)
{
    htri_t exists = H5Lexists(r->file, "channels", H5P_DEFAULT);
    if (exists <= 0)
        return gb_error_set(GB_EDATA, "'%s': gearbench-recording without a /channels group", r->path);
    H5O_info_t oinfo;
    if (H5Oget_info_by_name(r->file, "channels", &oinfo, H5P_DEFAULT) < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot read /channels", r->path);
    if (oinfo.type != H5O_TYPE_GROUP)
        return gb_error_set(GB_EDATA, "'%s': /channels is not a group", r->path);
    r->channels = H5Gopen2(r->file, "channels", H5P_DEFAULT);
    if (r->channels < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot open /channels", r->path);
    H5G_info_t ginfo;
    if (H5Gget_info(r->channels, &ginfo) < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot list /channels", r->path);
    /* A group's link count is file data: bound it by what the file could hold. */
    if (ginfo.nlinks > (hsize_t)r->file_size || ginfo.nlinks > SIZE_MAX / sizeof(char *))
        return gb_error_set(GB_EDATA, "'%s': /channels claims %llu entries", r->path,
                            (unsigned long long)ginfo.nlinks);
    r->order = H5_INDEX_CRT_ORDER;
    hid_t gcpl = H5Gget_create_plist(r->channels);
    unsigned flags = 0;
    if (gcpl < 0 || H5Pget_link_creation_order(gcpl, &flags) < 0 || !(flags & H5P_CRT_ORDER_INDEXED))
        r->order = H5_INDEX_NAME;
    if (gcpl >= 0)
        H5Pclose(gcpl);
    r->n_names = (size_t)ginfo.nlinks;
    r->names = calloc(r->n_names ? r->n_names : 1, sizeof *r->names);
    if (r->names == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < r->n_names; i++) {
        ssize_t len = H5Lget_name_by_idx(r->channels, ".", r->order, H5_ITER_INC, i, NULL, 0, H5P_DEFAULT);
        if (len <= 0 || len > NAME_MAX_BYTES)
            return gb_error_set(GB_EDATA, "'%s': cannot read the name of channel %zu", r->path, i);
        r->names[i] = malloc((size_t)len + 1);
        if (r->names[i] == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        if (H5Lget_name_by_idx(r->channels, ".", r->order, H5_ITER_INC, i, r->names[i],
                               (size_t)len + 1, H5P_DEFAULT) != len)
            return gb_error_set(GB_EDATA, "'%s': cannot read the name of channel %zu", r->path, i);
        if (!printable_utf8(r->names[i]))
            return gb_error_set(GB_EDATA, "'%s': the name of channel %zu is not printable UTF-8", r->path, i);
        /* Soft and external links could point anywhere, even into other files. */
        H5L_info_t linfo;
        if (H5Lget_info(r->channels, r->names[i], &linfo, H5P_DEFAULT) < 0 || linfo.type != H5L_TYPE_HARD)
            return gb_error_set(GB_EDATA, "'%s': /channels/%s is a link, not a dataset", r->path, r->names[i]);
    }
    return GB_OK;
}

/* The dataset's size and whether the file can plausibly hold it: a crafted header
 * must not make us allocate gigabytes for a few bytes of file. */
static int check_extent(reader *r, hid_t dset, const char *name, size_t *n_out)
{
    hid_t space = H5Dget_space(dset);
    if (space < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot read the shape of channel '%s'", r->path, name);
    int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[1] = { 0 };
    int ok = rank == 1 && H5Sget_simple_extent_dims(space, dims, NULL) == 1;
    H5Sclose(space);
    if (!ok)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' is not a 1-D dataset (rank %d)",
                            r->path, name, rank);
    hid_t type = H5Dget_type(dset);
    H5T_class_t cls = type >= 0 ? H5Tget_class(type) : H5T_NO_CLASS;
    size_t elem = type >= 0 ? H5Tget_size(type) : 0;
    if (type >= 0)
        H5Tclose(type);
    if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || elem == 0 || elem > 16)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' is not numeric (float32 or float64 expected)",
                            r->path, name);
    if (dims[0] > SIZE_MAX / sizeof(double))
        return gb_error_set(GB_EDATA, "'%s': channel '%s' claims %llu samples", r->path, name,
                            (unsigned long long)dims[0]);
    size_t n = (size_t)dims[0];
    if (n > 0) {
        hsize_t storage = H5Dget_storage_size(dset);
        hid_t dcpl = H5Dget_create_plist(dset);
        H5D_layout_t layout = dcpl >= 0 ? H5Pget_layout(dcpl) : H5D_LAYOUT_ERROR;
        if (dcpl >= 0)
            H5Pclose(dcpl);
        double need = (double)n * (double)elem;
        double have = (double)(storage < (hsize_t)r->file_size ? storage : (hsize_t)r->file_size);
        if (storage == 0)
            return gb_error_set(GB_EDATA, "'%s': channel '%s' has %zu samples but no stored data",
                                r->path, name, n);
        if (layout == H5D_CHUNKED ? need > have * MAX_COMPRESSION_RATIO : need > have)
            return gb_error_set(GB_EDATA, "'%s': channel '%s' claims %zu samples but the file "
                                "holds %.0f bytes of them (truncated?)", r->path, name, n, have);
    }
    *n_out = n;
    return GB_OK;
}

static int read_channel_attrs(reader *r, hid_t dset, const char *name, double *rate,
                              char **unit, int *ppr)
{
    char what[320];
    hid_t attr;
    int rc = attr_open(dset, "sample_rate", &attr, r->path);
    if (rc != GB_OK)
        return rc;
    if (attr < 0)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' has no sample_rate attribute", r->path, name);
    snprintf(what, sizeof what, "sample_rate of channel '%.256s'", name);
    rc = attr_read_double(attr, rate, NULL, what, r->path);
    H5Aclose(attr);
    if (rc != GB_OK)
        return rc;
    if (!isfinite(*rate) || *rate <= 0.0)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' has sample_rate %g (must be finite and > 0)",
                            r->path, name, *rate);
    if (!isnormal(*rate) || *rate < RATE_MIN_HZ || *rate > RATE_MAX_HZ)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' has sample_rate %g Hz (outside %g to %g Hz)",
                            r->path, name, *rate, RATE_MIN_HZ, RATE_MAX_HZ);

    if ((rc = attr_open(dset, "unit", &attr, r->path)) != GB_OK)
        return rc;
    if (attr >= 0) {
        snprintf(what, sizeof what, "unit of channel '%.256s'", name);
        rc = attr_read_string(attr, unit, what, r->path);
        H5Aclose(attr);
        if (rc != GB_OK)
            return rc;
        if (strlen(*unit) > UNIT_MAX || !printable_utf8(*unit))
            return gb_error_set(GB_EDATA, "'%s': channel '%s' has a unit that is not a printable "
                                "string of at most %d bytes", r->path, name, (int)UNIT_MAX);
    }

    *ppr = 0;
    if ((rc = attr_open(dset, "ppr", &attr, r->path)) != GB_OK)
        return rc;
    if (attr >= 0) {
        double v;
        snprintf(what, sizeof what, "ppr of channel '%.256s'", name);
        rc = attr_read_double(attr, &v, NULL, what, r->path);
        H5Aclose(attr);
        if (rc != GB_OK)
            return rc;
        if (!(v >= 1.0 && v <= PPR_MAX) || v != floor(v))
            return gb_error_set(GB_EDATA, "'%s': channel '%s' has ppr %g (must be an integer from 1 "
                                "to %d; a channel that is not a tach has no ppr)", r->path, name, v,
                                (int)PPR_MAX);
        *ppr = (int)v;
    }
    return GB_OK;
}

/* The dataset holds native floats: read as float, not via HDF5's float -> double
 * conversion, which goes through a bounce buffer chunk by chunk. For the native type
 * that conversion is a C cast, so widening ourselves gives the same bits (NaN payloads
 * included); other float formats keep HDF5's conversion. */
static int is_float32(hid_t dset)
{
    hid_t type = H5Dget_type(dset);
    if (type < 0)
        return 0;
    int yes = H5Tequal(type, H5T_NATIVE_FLOAT) > 0;
    H5Tclose(type);
    return yes;
}

/* f[n] floats stored in the upper half of out[n] -> out[i] = f[i], front to back in
 * blocks through a stack copy: block k writes bytes [8 b0, 8 b1) of the buffer, and
 * the first float not yet read sits at byte 4 n + 4 b1 >= 8 b1 since b1 <= n. */
static void widen_in_place(double *out, size_t n)
{
    enum { BLOCK = 1024 };
    const float *f = (const float *)(void *)out + n;
    float tmp[BLOCK];
    for (size_t b0 = 0; b0 < n; b0 += BLOCK) {
        size_t len = n - b0 < BLOCK ? n - b0 : BLOCK;
        memcpy(tmp, f + b0, len * sizeof *tmp);
        for (size_t i = 0; i < len; i++)
            out[b0 + i] = (double)tmp[i];
    }
}

/* ---- the direct chunk path ----
 * HDF5's own deflate filter inflates each chunk into a buffer the size of the
 * compressed data and doubles it by realloc (a copy), then copies the chunk out of its
 * cache (and converts float32 through a bounce buffer): for 8 channels of 1.5 M
 * float32 samples that was 40 % more CPU than the inflate itself. For the layout write_hdf5 produces we read the stored chunks
 * with H5Dread_chunk and undo the filters ourselves into buffers reused across
 * chunks. Whatever else a file holds (other filters or types, missing chunks, a chunk
 * that does not inflate to its exact size) falls back to H5Dread, which then reads it
 * or reports the error exactly as before. */

enum { DIRECT_MAX_CHUNK = 1 << 24 };   /* elements: bounds the reused buffers */

static int grow_buf(unsigned char **buf, size_t *cap, size_t need)
{
    if (need <= *cap)
        return 1;
    unsigned char *p = realloc(*buf, need);
    if (p == NULL)
        return 0;
    *buf = p;
    *cap = need;
    return 1;
}

/* The chunk dimension, element size (4 or 8) and filters when the dataset is chunked,
 * 1-D, IEEE float32 or float64 LE on a little-endian host (the native types: see
 * is_float32), and filtered by nothing, shuffle, deflate or shuffle then deflate,
 * optionally followed by fletcher32 (last: it covers the stored bytes):
 * *shuffle_at / *deflate_at / *fletcher_at = the filter's pipeline index or -1. */
static int direct_layout(hid_t dset, hsize_t *chunk, size_t *elem, int *shuffle_at, int *deflate_at,
                         int *fletcher_at)
{
    const uint16_t probe = 1;
    unsigned char little;
    memcpy(&little, &probe, 1);
    hid_t type = H5Dget_type(dset);
    *elem = 0;
    if (little == 1 && type >= 0) {
        if (H5Tequal(type, H5T_IEEE_F32LE) > 0 && H5Tequal(type, H5T_NATIVE_FLOAT) > 0)
            *elem = 4;
        else if (H5Tequal(type, H5T_IEEE_F64LE) > 0 && H5Tequal(type, H5T_NATIVE_DOUBLE) > 0)
            *elem = 8;
    }
    if (type >= 0)
        H5Tclose(type);
    int ok = *elem != 0;
    hid_t dcpl = ok ? H5Dget_create_plist(dset) : -1;
    ok = dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_chunk(dcpl, 1, chunk) == 1 &&
         chunk[0] > 0 && chunk[0] <= DIRECT_MAX_CHUNK;
    *shuffle_at = *deflate_at = *fletcher_at = -1;
    int nf = ok ? H5Pget_nfilters(dcpl) : -1;
    ok = ok && nf >= 0 && nf <= 3;
    for (int i = 0; ok && i < nf; i++) {
        unsigned flags = 0, cd[8];
        size_t ncd = 8;
        char fname[64];
        H5Z_filter_t f = H5Pget_filter2(dcpl, (unsigned)i, &flags, &ncd, cd, sizeof fname, fname, NULL);
        if (f == H5Z_FILTER_SHUFFLE && i == 0 && ncd >= 1 && cd[0] == *elem)
            *shuffle_at = i;
        else if (f == H5Z_FILTER_DEFLATE && *deflate_at < 0)
            *deflate_at = i;
        else if (f == H5Z_FILTER_FLETCHER32 && i == nf - 1)
            *fletcher_at = i;
        else
            ok = 0;
    }
    if (dcpl >= 0)
        H5Pclose(dcpl);
    return ok;
}

/* out[len] = values [first, first + len) of a chunk of c LE values of `elem` bytes (4:
 * float, 8: double), byte-shuffled (byte plane b of value i at bytes[b * c + i]) or not.
 * Vectorised by the compiler (the AVX2 clone: twice as wide); the same bits either way. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static void chunk_to_double(const unsigned char *bytes, size_t c, size_t elem, int shuffled,
                            size_t first, double *out, size_t len)
{
    if (elem == 4 && shuffled) {
        const unsigned char *b0 = bytes + first, *b1 = b0 + c, *b2 = b0 + 2 * c, *b3 = b0 + 3 * c;
        for (size_t i = 0; i < len; i++) {
            uint32_t u = (uint32_t)b0[i] | (uint32_t)b1[i] << 8 | (uint32_t)b2[i] << 16 |
                         (uint32_t)b3[i] << 24;
            float f;
            memcpy(&f, &u, sizeof f);
            out[i] = (double)f;
        }
    } else if (elem == 4) {
        for (size_t i = 0; i < len; i++) {
            float f;
            memcpy(&f, bytes + 4 * (first + i), sizeof f);
            out[i] = (double)f;
        }
    } else if (shuffled) {
        const unsigned char *b0 = bytes + first, *b1 = b0 + c, *b2 = b0 + 2 * c, *b3 = b0 + 3 * c;
        const unsigned char *b4 = b0 + 4 * c, *b5 = b0 + 5 * c, *b6 = b0 + 6 * c, *b7 = b0 + 7 * c;
        for (size_t i = 0; i < len; i++) {
            uint64_t u = (uint64_t)b0[i] | (uint64_t)b1[i] << 8 | (uint64_t)b2[i] << 16 |
                         (uint64_t)b3[i] << 24 | (uint64_t)b4[i] << 32 | (uint64_t)b5[i] << 40 |
                         (uint64_t)b6[i] << 48 | (uint64_t)b7[i] << 56;
            memcpy(out + i, &u, sizeof u);
        }
    } else {
        memcpy(out, bytes + 8 * first, len * sizeof *out);
    }
}

/* ---- one channel, range by range ----
 * Any range of a channel is read chunk by chunk: in our own layout a chunk is undone
 * here (H5Dread_chunk, libdeflate, unshuffle) and kept, so that the next ranges inside
 * it cost a conversion only; anything else (and any chunk the direct path refuses)
 * by an H5Dread of the range's hyperslab, float32 as floats in the upper half of the
 * range's buffer, then widened in place. The whole-recording read and the chain's
 * stream (gb_io_hdf5_stream_*) share it. A dataset that is not chunked is read in
 * pieces of PIECE_SAMPLES. */

enum { PIECE_SAMPLES = 65536 };

typedef struct h5_chan {
    gb_channel info;       /* name, unit (owned), rate, ppr, length; data NULL */
    hid_t dset;            /* open until the stream closes */
    size_t piece;          /* samples per chunk (PIECE_SAMPLES when not chunked) */
    int direct;            /* chunks undone here: direct_layout */
    size_t elem;           /* direct: 4 (float32) or 8 (float64) bytes */
    int shuffle_at, deflate_at, fletcher_at;
    int f32;               /* H5Dread: native float, read as floats and widened */
    /* direct: the last chunk undone, its plain bytes (elem * piece), kept for the next
     * reads inside it; the chunk the direct path refused, left to H5Dread */
    unsigned char *plain;
    size_t plain_k;        /* chunk index held in plain, SIZE_MAX: none */
    int plain_shuffled;
    size_t refused_k;      /* SIZE_MAX: none */
    /* the stream's reads (gb_io_hdf5_stream_read): the channel's own buffer of stored
     * bytes and inflater, so that a chunk is undone outside the lock while another
     * thread reads another channel (the whole-channel reads share the reader's) */
    unsigned char *raw;
    size_t raw_cap;
    struct libdeflate_decompressor *inflater;
} h5_chan;

typedef struct gb_h5_stream gb_h5_stream;
struct gb_h5_stream {
    reader r;
    h5_chan *ch;           /* the selected channels, in storage order */
    size_t n_ch;
};

/* GB_EDATA for a chunk whose Fletcher-32 does not match: samples [o, o + len). */
static int checksum_mismatch(const reader *r, const h5_chan *c, size_t o, size_t len)
{
    return gb_error_set(GB_EDATA, "'%s': channel '%s', samples %zu-%zu: checksum mismatch: the "
                        "file is corrupt", r->path, c->info.name, o, len > 0 ? o + len - 1 : o);
}

#if H5_VERSION_GE(1, 10, 3)
/* The stored bytes dst[stored] of chunk k of channel c (mask: the filters the writer
 * skipped) checked and undone into plain[elem * piece] (deflated: dst holds a deflate
 * stream, else the plain bytes themselves and plain == dst): 1 and *shuffled; 0 to leave
 * the chunk to H5Dread; -1 after gb_error_set when its checksum does not match.
 * Reads the channel's description only: safe outside the lock, on any thread. */
static int undo_bytes(const reader *r, const h5_chan *c, size_t k, const unsigned char *dst, size_t stored,
                      uint32_t mask, int deflated, struct libdeflate_decompressor *inflater,
                      unsigned char *plain, int *shuffled)
{
    const size_t plain_bytes = c->elem * c->piece;
    size_t bytes = stored;
    if (c->fletcher_at >= 0 && !(mask & (1u << c->fletcher_at))) {
        /* HDF5's filter: the checksum of the stored bytes, after them, little-endian */
        if (bytes < 4)
            return 0;
        bytes -= 4;
        const uint32_t have = (uint32_t)dst[bytes] | (uint32_t)dst[bytes + 1] << 8 |
                              (uint32_t)dst[bytes + 2] << 16 | (uint32_t)dst[bytes + 3] << 24;
        const uint32_t sum = gb_fletcher32(dst, bytes);
        if (have != sum && have != gb_fletcher32_reversed(sum)) {
            const size_t o = k * c->piece;
            const size_t len = c->info.length - o < c->piece ? c->info.length - o : c->piece;
            checksum_mismatch(r, c, o, len);
            return -1;
        }
    } else if (c->deflate_at < 0 && bytes != plain_bytes) {
        return 0;
    }
    if (deflated) {
        if (!(mask & (1u << c->deflate_at))) {
            /* HDF5's deflate filter stores zlib streams (header, adler32 trailer) */
            size_t got = 0;
            if (libdeflate_zlib_decompress(inflater, dst, bytes, plain, plain_bytes,
                                           &got) != LIBDEFLATE_SUCCESS || got != plain_bytes)
                return 0;
        } else {
            /* the writer skipped the filter for this chunk: stored as it is */
            if (bytes != plain_bytes)
                return 0;
            memcpy(plain, dst, plain_bytes);
        }
    }
    *shuffled = c->shuffle_at >= 0 && !(mask & (1u << c->shuffle_at));
    return 1;
}

/* The stored bytes dst[stored] of chunk k (mask: the filters the writer skipped)
 * checked and undone into c->plain (decode_chunk's result); raw: the deflate path's
 * buffer (dst is it when the chunk is deflated). Touches the channel and its buffers
 * only: safe outside the lock. */
static int undo_chunk(const reader *r, h5_chan *c, size_t k, unsigned char *dst, size_t stored,
                      uint32_t mask, const unsigned char *raw, struct libdeflate_decompressor *inflater)
{
    int shuffled = 0;
    int got = undo_bytes(r, c, k, dst, stored, mask, dst == raw, inflater, c->plain, &shuffled);
    if (got > 0) {
        c->plain_k = k;
        c->plain_shuffled = shuffled;
    }
    return got;
}

#endif

#if H5_VERSION_GE(1, 10, 3)
/* The stored size of chunk k of a direct channel, when the direct path may read it: 1;
 * 0 to leave it to H5Dread. Called under the lock. A stored chunk larger than the file,
 * or than deflate could have expanded it, is not ours to trust: H5Dread will judge it.
 * The size is the one H5Dread_chunk reads (the chunk index's record): in a corrupt file
 * H5Dget_chunk_storage_size can say less (a fuzzed file: 16 against the 17 bytes the
 * read then wrote past the buffer). Undeflated, it must be the plain size (and the
 * checksum's 4 bytes). */
static int stored_size(const reader *r, const h5_chan *c, size_t k, hsize_t *stored)
{
    const size_t plain_bytes = c->elem * c->piece;
    hsize_t off[1] = { (hsize_t)(k * c->piece) };
    *stored = 0;
#if H5_VERSION_GE(1, 10, 5)
    unsigned index_mask = 0;
    haddr_t addr = HADDR_UNDEF;
    if (H5Dget_chunk_info_by_coord(c->dset, off, &index_mask, &addr, stored) < 0 ||
        addr == HADDR_UNDEF || *stored == 0 ||
#else
    if (H5Dget_chunk_storage_size(c->dset, off, stored) < 0 || *stored == 0 ||
#endif
        *stored > (hsize_t)r->file_size || *stored > (hsize_t)plain_bytes + plain_bytes / 8 + 1024)
        return 0;
    if (c->deflate_at < 0 && *stored != plain_bytes + (c->fletcher_at >= 0 ? 4 : 0))
        return 0;
    return 1;
}
#endif

/* Chunk k of a direct channel undone into c->plain: 1; 0 to leave it to H5Dread; -1
 * after gb_error_set when its checksum does not match (H5Dread would refuse it too).
 * Called under the lock. `release`: the chunk's bytes go into the channel's own buffer
 * and the lock is let go before they are checked and inflated (nothing shared is
 * touched then): it returns without the lock; else the reader's buffer, locked
 * throughout. */
static int decode_chunk_locked(reader *r, h5_chan *c, size_t k, int release, unsigned char **dst_out,
                               hsize_t *stored, uint32_t *mask)
{
#if H5_VERSION_GE(1, 10, 3)
    const size_t plain_bytes = c->elem * c->piece;
    c->plain_k = SIZE_MAX;
    unsigned char **raw = release ? &c->raw : &r->raw;
    size_t *raw_cap = release ? &c->raw_cap : &r->raw_cap;
    struct libdeflate_decompressor **inflater = release ? &c->inflater : &r->inflater;
    /* 4 bytes more: an undeflated chunk lands here with its checksum */
    if (c->plain == NULL && (c->plain = malloc(plain_bytes + 4)) == NULL)
        return 0;
    if (c->deflate_at >= 0 && *inflater == NULL && (*inflater = libdeflate_alloc_decompressor()) == NULL)
        return 0;
    hsize_t off[1] = { (hsize_t)(k * c->piece) };
    *stored = 0;
    *mask = 0;
    if (!stored_size(r, c, k, stored))
        return 0;
    /* without deflate in the pipeline a chunk lands in plain directly */
    unsigned char *dst = c->plain;
    if (c->deflate_at >= 0) {
        if (!grow_buf(raw, raw_cap, (size_t)*stored))
            return 0;
        dst = *raw;
    }
    if (H5Dread_chunk(c->dset, H5P_DEFAULT, off, mask, dst) < 0)
        return 0;
    *dst_out = dst;
    return 1;
#else
    (void)r; (void)c; (void)k; (void)release; (void)dst_out; (void)stored; (void)mask;
    return 0;
#endif
}

static int decode_chunk(reader *r, h5_chan *c, size_t k, int release)
{
    unsigned char *dst = NULL;
    hsize_t stored = 0;
    uint32_t mask = 0;
    int fetched = decode_chunk_locked(r, c, k, release, &dst, &stored, &mask);
    if (release)
        gb_io_hdf5_unlock();
    if (!fetched)
        return 0;
#if H5_VERSION_GE(1, 10, 3)
    return undo_chunk(r, c, k, dst, (size_t)stored, mask, release ? c->raw : r->raw,
                      release ? c->inflater : r->inflater);
#else
    return 0;
#endif
}

/* out[len] = samples [o, o + len) of the channel by H5Dread; GB_EDATA naming it. */
static int read_hyperslab(reader *r, const h5_chan *c, size_t o, double *out, size_t len)
{
    hsize_t start[1] = { (hsize_t)o }, count[1] = { (hsize_t)len };
    hid_t fspace = H5Dget_space(c->dset);
    hid_t mspace = H5Screate_simple(1, count, NULL);
    int ok = fspace >= 0 && mspace >= 0 &&
             H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, count, NULL) >= 0 &&
             H5Dread(c->dset, c->f32 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT,
                     c->f32 ? (void *)((float *)(void *)out + len) : (void *)out) >= 0;
    h5_msg m;
    if (!ok)
        h5_last_error(&m);
    if (mspace >= 0)
        H5Sclose(mspace);
    if (fspace >= 0)
        H5Sclose(fspace);
    if (!ok && m.fletcher)
        return checksum_mismatch(r, c, o, len);
    if (!ok)
        return gb_error_set(GB_EDATA, "'%s': cannot read channel '%s': %s", r->path, c->info.name,
                            m.text[0] ? m.text : "corrupt or truncated data");
    if (c->f32)
        widen_in_place(out, len);
    return GB_OK;
}

/* Open dataset `name`, check its shape and attributes, choose how to read it. */
static int open_chan(reader *r, const char *name, h5_chan *c)
{
    memset(c, 0, sizeof *c);
    c->dset = -1;
    H5O_info_t oinfo;
    if (H5Oget_info_by_name(r->channels, name, &oinfo, H5P_DEFAULT) < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot read /channels/%s", r->path, name);
    if (oinfo.type != H5O_TYPE_DATASET)
        return gb_error_set(GB_EDATA, "'%s': /channels/%s is not a dataset", r->path, name);
    c->dset = H5Dopen2(r->channels, name, H5P_DEFAULT);
    if (c->dset < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot open channel '%s'", r->path, name);
    c->info.name = strdup(name);
    if (c->info.name == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t n = 0;
    char *unit = NULL;
    int rc = check_extent(r, c->dset, name, &n);
    if (rc == GB_OK)
        rc = read_channel_attrs(r, c->dset, name, &c->info.sample_rate, &unit, &c->info.ppr);
    if (rc == GB_OK && unit == NULL && (unit = strdup("")) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    c->info.unit = unit;
    c->info.length = n;
    if (rc != GB_OK)
        return rc;
    hsize_t chunk[1] = { 0 };
    c->direct = direct_layout(c->dset, chunk, &c->elem, &c->shuffle_at, &c->deflate_at, &c->fletcher_at);
    if (!c->direct) {
        hid_t dcpl = H5Dget_create_plist(c->dset);
        if (dcpl < 0 || H5Pget_layout(dcpl) != H5D_CHUNKED || H5Pget_chunk(dcpl, 1, chunk) != 1 ||
            chunk[0] == 0 || chunk[0] > DIRECT_MAX_CHUNK)
            chunk[0] = PIECE_SAMPLES;
        if (dcpl >= 0)
            H5Pclose(dcpl);
        c->f32 = is_float32(c->dset);
    }
    c->piece = (size_t)chunk[0];
    c->plain_k = c->refused_k = SIZE_MAX;
    return GB_OK;
}

/* out[len] = samples [o, o + len) of the channel, chunk by chunk: from the chunk held
 * undone (decoding it first when it is another), or by H5Dread. `release` 0: called
 * under the lock. `release` 1 (the stream's reads, each channel on one thread): called
 * without it, and takes it only for HDF5's calls (decode_chunk lets it go before it
 * inflates), so that the conversion of the chunk held, which touches this channel's
 * buffers only, runs while other threads read other channels. */
static int read_range(reader *r, h5_chan *c, size_t o, double *out, size_t len, int release)
{
    while (len > 0) {
        const size_t k = o / c->piece, first = o - k * c->piece;
        const size_t m = c->piece - first < len ? c->piece - first : len;
        int got = 0;
        if (c->direct && k != c->refused_k && k == c->plain_k) {
            got = 1;
        } else if (c->direct && k != c->refused_k) {
            if (release)
                gb_io_hdf5_lock();
            got = decode_chunk(r, c, k, release);   /* released: returns unlocked */
        }
        if (got < 0)
            return gb_error_code();
        if (got > 0) {
            chunk_to_double(c->plain, c->piece, c->elem, c->plain_shuffled, first, out, m);
        } else {
            if (c->direct)
                c->refused_k = k;
            if (release)
                gb_io_hdf5_lock();
            int rc = read_hyperslab(r, c, o, out, m);
            if (release) {
                rc = h5_say_checksum(rc);
                gb_io_hdf5_unlock();
            }
            if (rc != GB_OK)
                return rc;
        }
        o += m;
        out += m;
        len -= m;
    }
    return GB_OK;
}

static void close_reader(reader *r)
{
    if (r->channels >= 0)
        H5Gclose(r->channels);
    if (r->file >= 0)
        H5Fclose(r->file);
    r->channels = r->file = -1;
    H5Eclear2(H5E_DEFAULT);
}

static void gb_io_hdf5_stream_close(gb_h5_stream *s)
{
    if (s == NULL)
        return;
    gb_io_hdf5_lock();
    for (size_t i = 0; i < s->n_ch; i++)
        if (s->ch[i].dset >= 0)
            H5Dclose(s->ch[i].dset);
    close_reader(&s->r);
    gb_io_hdf5_unlock();
    for (size_t i = 0; i < s->n_ch; i++) {
        free((char *)s->ch[i].info.name);
        free((char *)s->ch[i].info.unit);
        free(s->ch[i].plain);
        free(s->ch[i].raw);
        libdeflate_free_decompressor(s->ch[i].inflater);
    }
    free(s->ch);
    for (size_t i = 0; s->r.names != NULL && i < s->r.n_names; i++)
        free(s->r.names[i]);
    free(s->r.names);
    free(s->r.raw);
    libdeflate_free_decompressor(s->r.inflater);
    free((char *)s->r.path);
    free(s);
}

static gb_h5_stream *gb_io_hdf5_stream_open(const char *path, off_t file_size, const gb_read_options *opt)
{
    gb_h5_stream *s = calloc(1, sizeof *s);
    char *owned = strdup(path);
    if (s == NULL || owned == NULL) {
        free(s);
        free(owned);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->r = (reader){ .path = owned, .file_size = file_size, .file = -1, .channels = -1 };
    reader *r = &s->r;
    gb_io_hdf5_lock();
    int rc = GB_OK;
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    /* Strong close: whatever a failed read left open goes with the file. */
    if (fapl >= 0)
        H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
    r->file = H5Fopen(path, H5F_ACC_RDONLY, fapl);
    /* Taken before any other call: a successful call clears the error stack. */
    if (r->file < 0) {
        h5_msg m;
        rc = gb_error_set(GB_EDATA, "cannot read '%s' as HDF5 (truncated or corrupt): %s", path,
                          h5_last_error(&m)[0] ? m.text : "unknown error");
    }
    if (fapl >= 0)
        H5Pclose(fapl);
    if (rc == GB_OK)
        rc = check_root(r);
    if (rc == GB_OK)
        rc = list_channels(r);
    if (rc == GB_OK)
        rc = gb_io_selection_missing(opt, path, (const char *const *)r->names, r->n_names);
    if (rc == GB_OK && (s->ch = calloc(r->n_names ? r->n_names : 1, sizeof *s->ch)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; rc == GB_OK && i < r->n_names; i++) {
        if (gb_io_selected(opt, r->names[i])) {
            rc = open_chan(r, r->names[i], &s->ch[s->n_ch]);
            s->n_ch++;
        }
    }
    rc = h5_say_checksum(rc);
    gb_io_hdf5_unlock();
    if (rc != GB_OK) {
        gb_io_hdf5_stream_close(s);
        return NULL;
    }
    return s;
}

static size_t gb_io_hdf5_stream_count(const gb_h5_stream *s)
{
    return s->n_ch;
}

static const gb_channel *gb_io_hdf5_stream_info(const gb_h5_stream *s, size_t i)
{
    return &s->ch[i].info;
}

static int gb_io_hdf5_stream_read(gb_h5_stream *s, size_t i, size_t o, double *out, size_t len)
{
    /* the lock is taken for HDF5's calls only, and the chunks are inflated and
     * converted outside it (read_range), so that the chain's threads, each reading its
     * own channels, inflate and convert in parallel */
    return read_range(&s->r, &s->ch[i], o, out, len, 1);
}

/* ---- a channel read whole on several threads ----
 * Each of gb_threads() threads takes the next chunk, fetches its stored bytes under the
 * lock (H5Dread_chunk: HDF5 is not thread-safe) into its own buffer, lets the lock go,
 * and checks, inflates and converts them into the chunk's own part of out[] (each its
 * own bits: the same on any count), so that one thread's fetch overlaps the others'
 * inflating. Any chunk the direct path refuses is then read by H5Dread, in order, under
 * the lock; the first failing chunk (the lowest) reports, as the chunk-by-chunk read
 * would. */
enum { PARALLEL_MIN_CHUNKS = 4 };

#if H5_VERSION_GE(1, 10, 3)
enum { UNDO_MAX_THREADS = 16 };

typedef struct undo_job {
    reader *r;
    const h5_chan *c;
    signed char *state;         /* [nk] 1: undone; 0: H5Dread; -1: checksum */
    double *out;
    size_t n;
    int deflated;
    /* each thread's stored bytes, inflater and plain chunk */
    unsigned char *raw[UNDO_MAX_THREADS];
    size_t raw_cap[UNDO_MAX_THREADS];
    struct libdeflate_decompressor *inflater[UNDO_MAX_THREADS];
    unsigned char *plain[UNDO_MAX_THREADS];
} undo_job;

/* chunk k fetched (under the lock), checked, inflated and converted into its part of
 * out[] (thread t's buffers, outside the lock) */
static void undo_one(void *ctx, size_t k, int t)
{
    undo_job *j = ctx;
    const h5_chan *c = j->c;
    j->state[k] = 0;
    if (j->deflated && (j->inflater[t] == NULL || j->plain[t] == NULL))
        return;
    hsize_t off[1] = { (hsize_t)(k * c->piece) }, stored = 0;
    uint32_t mask = 0;
    pthread_mutex_lock(&hdf5_mutex);
    int fetched = stored_size(j->r, c, k, &stored) &&
                  grow_buf(&j->raw[t], &j->raw_cap[t], (size_t)stored + 4) &&
                  H5Dread_chunk(c->dset, H5P_DEFAULT, off, &mask, j->raw[t]) >= 0;
    pthread_mutex_unlock(&hdf5_mutex);
    if (!fetched)
        return;
    unsigned char *bytes = j->raw[t];
    unsigned char *p = j->deflated ? j->plain[t] : bytes;
    int sh = 0;
    int got = undo_bytes(j->r, c, k, bytes, (size_t)stored, mask, j->deflated, j->inflater[t], p, &sh);
    if (got > 0) {
        const size_t o = k * c->piece, m = j->n - o < c->piece ? j->n - o : c->piece;
        chunk_to_double(p, c->piece, c->elem, sh, 0, j->out + o, m);
    }
    j->state[k] = (signed char)(got > 0 ? 1 : got < 0 ? -1 : 0);
}

/* GB_OK, an error (set), or GB_ENOTIMPL (not set) when the channel is not read so.
 * Called under the lock (held on return); the threads take it chunk by chunk. The
 * memory beyond out[]: one stored and one plain chunk per thread. */
static int load_parallel(reader *r, h5_chan *c, double *out, size_t n)
{
    const size_t nk = (n + c->piece - 1) / c->piece, plain_bytes = c->elem * c->piece;
    int nt = gb_threads();
    if (!c->direct || nk < PARALLEL_MIN_CHUNKS || nt < 2)
        return GB_ENOTIMPL;
    if (nt > UNDO_MAX_THREADS)
        nt = UNDO_MAX_THREADS;
    const int deflated = c->deflate_at >= 0;
    undo_job job = { .r = r, .c = c, .out = out, .n = n, .deflated = deflated };
    if ((job.state = calloc(nk, 1)) == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    /* each thread its inflater and plain buffer: a thread without them leaves its
     * chunks to H5Dread */
    for (int t = 0; deflated && t < nt; t++) {
        job.inflater[t] = libdeflate_alloc_decompressor();
        job.plain[t] = malloc(plain_bytes);
    }
    pthread_mutex_unlock(&hdf5_mutex);
    gb_parallel_for(nk, nt, undo_one, &job);
    pthread_mutex_lock(&hdf5_mutex);
    for (int t = 0; t < nt; t++) {
        free(job.raw[t]);
        free(job.plain[t]);
        libdeflate_free_decompressor(job.inflater[t]);
    }
    int rc = GB_OK;
    for (size_t k = 0; rc == GB_OK && k < nk; k++) {
        const size_t o = k * c->piece, m = n - o < c->piece ? n - o : c->piece;
        if (job.state[k] < 0)
            rc = checksum_mismatch(r, c, o, m);
        else if (job.state[k] == 0)
            rc = read_hyperslab(r, c, o, out + o, m);
    }
    free(job.state);
    return rc;
}
#else
static int load_parallel(reader *r, h5_chan *c, double *out, size_t n)
{
    (void)r; (void)c; (void)out; (void)n;
    return GB_ENOTIMPL;
}
#endif

static int gb_io_hdf5_stream_load(gb_h5_stream *s, size_t i, double **data)
{
    h5_chan *c = &s->ch[i];
    const size_t n = c->info.length;
    *data = NULL;
    if (n == 0)
        return GB_OK;
    double *x = gb_big_alloc(n * sizeof *x);
    if (x == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)", c->info.name, n);
    gb_io_hdf5_lock();
    int rc = load_parallel(&s->r, c, x, n);
    if (rc == GB_ENOTIMPL)
        rc = read_range(&s->r, c, 0, x, n, 0);
    rc = h5_say_checksum(rc);
    gb_io_hdf5_unlock();
    /* read whole: its chunk is not needed again */
    free(c->plain);
    c->plain = NULL;
    c->plain_k = SIZE_MAX;
    if (rc != GB_OK) {
        free(x);
        return rc;
    }
    *data = x;
    return GB_OK;
}

static int read_meta(reader *r, gb_recording *rec)
{
    htri_t exists = H5Lexists(r->file, "meta", H5P_DEFAULT);
    if (exists < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot look for /meta", r->path);
    if (exists == 0)
        return GB_OK;
    H5O_info_t oinfo;
    if (H5Oget_info_by_name(r->file, "meta", &oinfo, H5P_DEFAULT) < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot read /meta", r->path);
    if (oinfo.type != H5O_TYPE_GROUP)
        return gb_error_set(GB_EDATA, "'%s': /meta is not a group", r->path);
    hid_t meta = H5Gopen2(r->file, "meta", H5P_DEFAULT);
    if (meta < 0)
        return gb_error_set(GB_EDATA, "'%s': cannot open /meta", r->path);
    H5_index_t order = H5_INDEX_CRT_ORDER;
    hid_t gcpl = H5Gget_create_plist(meta);
    unsigned flags = 0;
    if (gcpl < 0 || H5Pget_attr_creation_order(gcpl, &flags) < 0 || !(flags & H5P_CRT_ORDER_INDEXED))
        order = H5_INDEX_NAME;
    if (gcpl >= 0)
        H5Pclose(gcpl);
    int rc = GB_OK;
    for (hsize_t i = 0; rc == GB_OK && i < oinfo.num_attrs; i++) {
        hid_t attr = H5Aopen_by_idx(meta, ".", order, H5_ITER_INC, i, H5P_DEFAULT, H5P_DEFAULT);
        if (attr < 0) {
            rc = gb_error_set(GB_EDATA, "'%s': cannot read /meta attribute %llu", r->path,
                              (unsigned long long)i);
            break;
        }
        char key[1024];
        ssize_t klen = H5Aget_name(attr, sizeof key, key);
        hid_t type = H5Aget_type(attr);
        H5T_class_t cls = type >= 0 ? H5Tget_class(type) : H5T_NO_CLASS;
        if (type >= 0)
            H5Tclose(type);
        if (klen <= 0 || (size_t)klen >= sizeof key) {
            rc = gb_error_set(GB_EDATA, "'%s': a /meta attribute has an unreadable name", r->path);
        } else if (!attr_is_single(attr)) {
            /* Arrays and compounds have no place in our key -> value metadata: they
             * are left out rather than refusing an otherwise good recording. */
        } else if (cls == H5T_STRING) {
            char *s = NULL;
            char what[1100];
            snprintf(what, sizeof what, "/meta attribute '%s'", key);
            rc = attr_read_string(attr, &s, what, r->path);
            if (rc == GB_OK)
                rc = gb_recording_set_meta_string(rec, key, s);
            free(s);
        } else if (cls == H5T_INTEGER || cls == H5T_FLOAT) {
            double v;
            char what[1100];
            snprintf(what, sizeof what, "/meta attribute '%s'", key);
            rc = attr_read_double(attr, &v, NULL, what, r->path);
            if (rc == GB_OK)
                rc = gb_recording_set_meta_number(rec, key, v);
        }
        H5Aclose(attr);
    }
    H5Gclose(meta);
    return rc;
}

/* ---- writing ---- */

/* The file-access properties every writer of this file uses (the whole-recording one
 * below and any chunk-by-chunk one): a new fapl (H5Pclose it), or -1. */
static hid_t gb_io_hdf5_fapl_create(void)
{
    /* v1.10 objects only (superblock 3, object header 2, fixed/extensible-array chunk
     * indexes): every piece of metadata carries a checksum HDF5 verifies as it reads. */
    return gb_io_hdf5_fapl_bounds(H5F_LIBVER_V110, H5F_LIBVER_V110);
}

/* (hdf5_pieces.h) Strong close: whatever a failed call left open goes with the file. */
hid_t gb_io_hdf5_fapl_bounds(H5F_libver_t low, H5F_libver_t high)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl >= 0 && (H5Pset_libver_bounds(fapl, low, high) < 0 ||
                      H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0)) {
        H5Pclose(fapl);
        fapl = -1;
    }
    return fapl;
}

/* The file-creation properties of every file we write: the root group without
 * creation/modification times, as every object we create, so that the same recording
 * makes the same bytes. A new fcpl (H5Pclose it), or -1. */
static hid_t gb_io_hdf5_fcpl_create(void)
{
    return gb_io_hdf5_fcpl_userblock(0);
}

/* (hdf5_pieces.h) */
hid_t gb_io_hdf5_fcpl_userblock(hsize_t userblock)
{
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    if (fcpl >= 0 && (H5Pset_obj_track_times(fcpl, 0) < 0 ||
                      (userblock > 0 && H5Pset_userblock(fcpl, userblock) < 0))) {
        H5Pclose(fcpl);
        fcpl = -1;
    }
    return fcpl;
}

/* The dataset-creation properties of every channel we write: `chunk` samples per
 * chunk (0: contiguous, no filters: a zero-length channel), shuffle + deflate `level`
 * when level > 0, then fletcher32. Extendible datasets take the same (the chunk size
 * is then free). A new dcpl (H5Pclose it), or -1. */
static hid_t gb_io_hdf5_dcpl_create(size_t chunk, int level)
{
    const hsize_t dim[1] = { chunk };
    return gb_io_hdf5_dcpl_chunks(chunk == 0 ? 0 : 1, dim, level);
}

/* (hdf5_pieces.h) */
hid_t gb_io_hdf5_dcpl_chunks(int rank, const hsize_t *chunk, int level)
{
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    /* no creation/modification times: the same recording makes the same bytes */
    if (dcpl >= 0 && H5Pset_obj_track_times(dcpl, 0) < 0) {
        H5Pclose(dcpl);
        return -1;
    }
    if (dcpl < 0 || rank == 0)
        return dcpl;
    /* fletcher32 last, so that it covers the bytes as stored */
    if (H5Pset_chunk(dcpl, rank, chunk) < 0 ||
        (level > 0 && (H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, (unsigned)level) < 0)) ||
        H5Pset_fletcher32(dcpl) < 0) {
        H5Pclose(dcpl);
        dcpl = -1;
    }
    return dcpl;
}

static int write_string_attr(hid_t obj, const char *name, const char *value)
{
    /* Fixed-length, NUL-padded UTF-8 (h5py reads it as bytes): stored in the object
     * header, whose checksum covers it, where a variable-length string would live in
     * the global heap, which has none. An empty string takes one NUL byte. */
    const size_t len = strlen(value);
    hid_t type = H5Tcopy(H5T_C_S1);
    hid_t space = H5Screate(H5S_SCALAR);
    int ok = type >= 0 && space >= 0 && H5Tset_size(type, len > 0 ? len : 1) >= 0 &&
             H5Tset_strpad(type, H5T_STR_NULLPAD) >= 0 && H5Tset_cset(type, H5T_CSET_UTF8) >= 0;
    hid_t attr = ok ? H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
    ok = attr >= 0 && H5Awrite(attr, type, len > 0 ? value : "") >= 0;
    if (attr >= 0)
        H5Aclose(attr);
    if (space >= 0)
        H5Sclose(space);
    if (type >= 0)
        H5Tclose(type);
    return ok ? GB_OK : GB_EIO;
}

static int write_scalar_attr(hid_t obj, const char *name, hid_t file_type, hid_t mem_type,
                             const void *value)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = space >= 0 ? H5Acreate2(obj, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
    int ok = attr >= 0 && H5Awrite(attr, mem_type, value) >= 0;
    if (attr >= 0)
        H5Aclose(attr);
    if (space >= 0)
        H5Sclose(space);
    return ok ? GB_OK : GB_EIO;
}

/* Channel c's dataset (c->length samples, its attributes, no data yet) in group: the
 * layout every writer of ours gives a channel (the whole write and the appender).
 * -1 after gb_error_set. */
static hid_t create_channel(hid_t group, const gb_channel *c, int float32, int level, const char *path)
{
    hsize_t dims[1] = { c->length };
    hid_t space = H5Screate_simple(1, dims, NULL);
    /* A zero-length dataset cannot be chunked with a fixed extent (and has no data to
     * checksum): contiguous. */
    hid_t dcpl = gb_io_hdf5_dcpl_create(c->length < CHUNK_SAMPLES ? c->length : CHUNK_SAMPLES, level);
    if (space < 0 || dcpl < 0) {
        if (space >= 0) H5Sclose(space);
        if (dcpl >= 0) H5Pclose(dcpl);
        gb_error_set(GB_EIO, "cannot write '%s': channel '%s'", path, c->name);
        return -1;
    }
    hid_t ftype = float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE;
    hid_t dset = H5Dcreate2(group, c->name, ftype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (dset < 0) {
        h5_msg m;
        gb_error_set(GB_EIO, "cannot write '%s': cannot create channel '%s': %s", path, c->name,
                     h5_last_error(&m));
    } else if (write_scalar_attr(dset, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &c->sample_rate) != GB_OK ||
               (c->unit[0] != '\0' && write_string_attr(dset, "unit", c->unit) != GB_OK) ||
               (c->ppr > 0 && write_scalar_attr(dset, "ppr", H5T_STD_I32LE, H5T_NATIVE_INT, &c->ppr) != GB_OK)) {
        gb_error_set(GB_EIO, "cannot write '%s': attributes of channel '%s'", path, c->name);
        H5Dclose(dset);
        dset = -1;
    }
    H5Pclose(dcpl);
    H5Sclose(space);
    return dset;
}

static int write_channel(hid_t group, const gb_channel *c, int float32, int level, const char *path)
{
    hid_t dset = create_channel(group, c, float32, level, path);
    if (dset < 0)
        return gb_error_code();
    int rc = GB_OK;
    if (c->length > 0 && H5Dwrite(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c->data) < 0) {
        h5_msg m;
        rc = gb_error_set(GB_EIO, "cannot write '%s': channel '%s': %s", path, c->name, h5_last_error(&m));
    }
    H5Dclose(dset);
    return rc;
}

static int write_meta(hid_t file, const gb_recording *rec, const char *path)
{
    size_t n = gb_recording_meta_count(rec);
    if (n == 0)
        return GB_OK;
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    if (gcpl >= 0) {
        H5Pset_attr_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
        H5Pset_obj_track_times(gcpl, 0);
    }
    hid_t meta = H5Gcreate2(file, "meta", H5P_DEFAULT, gcpl, H5P_DEFAULT);
    if (gcpl >= 0)
        H5Pclose(gcpl);
    if (meta < 0)
        return gb_error_set(GB_EIO, "cannot write '%s': cannot create /meta", path);
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < n; i++) {
        int is_number;
        const char *key = gb_recording_meta_key(rec, i, &is_number);
        if (is_number) {
            double v;
            gb_recording_get_meta_number(rec, key, &v);
            rc = write_scalar_attr(meta, key, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
        } else {
            const char *s;
            gb_recording_get_meta_string(rec, key, &s);
            rc = write_string_attr(meta, key, s);
        }
        if (rc != GB_OK)
            rc = gb_error_set(GB_EIO, "cannot write '%s': metadata '%s'", path, key);
    }
    H5Gclose(meta);
    return rc;
}

/* A channel HDF5 would take as a path (or refuse), or that the reader would refuse, is
 * refused before anything is written (the whole write and the appender). */
static int check_channel(const gb_channel *c, const char *path)
{
    if (strchr(c->name, '/') != NULL || strcmp(c->name, ".") == 0 || c->name[0] == '\0')
        return gb_error_set(GB_EINVAL, "cannot write '%s': channel name '%s' is not a valid "
                            "HDF5 dataset name (no '/', not '.')", path, c->name);
    if (strlen(c->name) > NAME_MAX_BYTES || !printable_utf8(c->name))
        return gb_error_set(GB_EINVAL, "cannot write '%s': channel name '%s' is not printable "
                            "UTF-8 of at most %d bytes", path, c->name, (int)NAME_MAX_BYTES);
    if (strlen(c->unit) > UNIT_MAX || !printable_utf8(c->unit))
        return gb_error_set(GB_EINVAL, "cannot write '%s': the unit of channel '%s' is not "
                            "printable UTF-8 of at most %d bytes", path, c->name, (int)UNIT_MAX);
    if (!(c->sample_rate >= RATE_MIN_HZ && c->sample_rate <= RATE_MAX_HZ))
        return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has sample rate %g Hz "
                            "(outside %g to %g Hz)", path, c->name, c->sample_rate, RATE_MIN_HZ, RATE_MAX_HZ);
    if (c->ppr > PPR_MAX)
        return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has ppr %d (at most %d)",
                            path, c->name, c->ppr, (int)PPR_MAX);
    return GB_OK;
}

static int check_names(const gb_recording *rec, const char *path)
{
    for (size_t i = 0; i < gb_recording_count(rec); i++) {
        gb_channel c;
        gb_recording_channel(rec, i, &c);
        if (c.length > 0 && c.data == NULL)
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has no data", path, c.name);
        int rc = check_channel(&c, path);
        if (rc != GB_OK)
            return rc;
    }
    for (size_t i = 0; i < gb_recording_meta_count(rec); i++)
        if (strcmp(gb_recording_meta_key(rec, i, NULL), ".") == 0)
            return gb_error_set(GB_EINVAL, "cannot write '%s': metadata key '.' is not valid", path);
    return GB_OK;
}

/* The root attributes and /channels (returned, -1 after gb_error_set). */
static hid_t create_layout(hid_t file, const char *path)
{
    int version = 1;
    if (write_string_attr(file, "format", FORMAT_NAME) != GB_OK ||
        write_scalar_attr(file, "version", H5T_STD_I32LE, H5T_NATIVE_INT, &version) != GB_OK) {
        gb_error_set(GB_EIO, "cannot write '%s': root attributes", path);
        return -1;
    }
    /* Creation order keeps the channels in the order they were added. */
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    if (gcpl >= 0) {
        H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
        H5Pset_obj_track_times(gcpl, 0);
    }
    hid_t group = H5Gcreate2(file, "channels", H5P_DEFAULT, gcpl, H5P_DEFAULT);
    if (gcpl >= 0)
        H5Pclose(gcpl);
    if (group < 0)
        gb_error_set(GB_EIO, "cannot write '%s': cannot create /channels", path);
    return group;
}

/* The file is built in memory by HDF5's core driver and written out by us. With the
 * sec2 driver a failed write (disk full) makes H5Fclose fail, and HDF5 1.10 then
 * leaves a dangling file id that crashes the process at exit; in memory, closing
 * cannot fail on I/O, and our own fwrite reports the error cleanly. The image
 * callbacks hand us the driver's buffer at close, so the image is not copied. */
typedef struct image {
    void *buf;     /* the core driver's buffer, kept when the file closes */
    size_t size;
    int kept;
} image;

static void *image_realloc(void *ptr, size_t size, H5FD_file_image_op_t op, void *udata)
{
    (void)op;
    image *im = udata;
    void *p = realloc(ptr, size);
    if (p != NULL && (ptr == NULL || ptr == im->buf)) {
        im->buf = p;
        im->size = size;
    }
    return p;
}

static void *image_malloc(size_t size, H5FD_file_image_op_t op, void *udata)
{
    return image_realloc(NULL, size, op, udata);
}

static void *image_memcpy(void *dest, const void *src, size_t size, H5FD_file_image_op_t op, void *udata)
{
    (void)op;
    (void)udata;
    return memcpy(dest, src, size);
}

static herr_t image_free(void *ptr, H5FD_file_image_op_t op, void *udata)
{
    image *im = udata;
    if (ptr != NULL && ptr == im->buf && op == H5FD_FILE_IMAGE_OP_FILE_CLOSE)
        im->kept = 1;
    else
        free(ptr);
    return 0;
}

static void *image_udata_copy(void *udata) { return udata; }
static herr_t image_udata_free(void *udata) { (void)udata; return 0; }

static int write_hdf5(const gb_recording *rec, const char *path, int float32, int level)
{
    int rc = check_names(rec, path);
    if (rc != GB_OK)
        return rc;
    gb_atomic_file *af = gb_atomic_open(path);
    if (af == NULL)
        return gb_error_code();
    image im = { NULL, 0, 0 };
    H5FD_file_image_callbacks_t callbacks = { image_malloc, image_memcpy, image_realloc, image_free,
                                              image_udata_copy, image_udata_free, &im };
    gb_io_hdf5_lock();
    hid_t fapl = gb_io_hdf5_fapl_create();
    /* Grow the image 4 MiB at a time (glibc's realloc moves big blocks by mremap). */
    if (fapl < 0 || H5Pset_fapl_core(fapl, (size_t)4 << 20, 0) < 0 || H5Pset_file_image_callbacks(fapl, &callbacks) < 0)
        rc = gb_error_set(GB_ENOMEM, "cannot set up the HDF5 writer for '%s'", path);
    /* The name only identifies the in-memory file; nothing is written under it. */
    hid_t fcpl = rc == GB_OK ? gb_io_hdf5_fcpl_create() : -1;
    if (rc == GB_OK && fcpl < 0)
        rc = gb_error_set(GB_ENOMEM, "cannot set up the HDF5 writer for '%s'", path);
    hid_t file = rc == GB_OK ? H5Fcreate(gb_atomic_temp_path(af), H5F_ACC_TRUNC, fcpl, fapl) : -1;
    if (rc == GB_OK && file < 0) {
        h5_msg m;
        rc = gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, h5_last_error(&m));
    }
    /* closed after the error stack was read: every HDF5 call clears it */
    if (fcpl >= 0)
        H5Pclose(fcpl);
    if (fapl >= 0)
        H5Pclose(fapl);
    hid_t group = rc == GB_OK ? create_layout(file, path) : -1;
    if (rc == GB_OK && group < 0)
        rc = gb_error_code();
    for (size_t i = 0; rc == GB_OK && i < gb_recording_count(rec); i++) {
        gb_channel c;
        gb_recording_channel(rec, i, &c);
        rc = write_channel(group, &c, float32, level, path);
    }
    if (group >= 0)
        H5Gclose(group);
    if (rc == GB_OK)
        rc = write_meta(file, rec, path);
    /* After a flush the first `eoa` bytes of the buffer are the complete file. */
    ssize_t image_size = -1;
    if (rc == GB_OK && (H5Fflush(file, H5F_SCOPE_LOCAL) < 0 || (image_size = H5Fget_file_image(file, NULL, 0)) <= 0)) {
        h5_msg m;
        rc = gb_error_set(GB_ENOMEM, "cannot write '%s': %s", path, h5_last_error(&m));
    }
    if (file >= 0 && H5Fclose(file) < 0 && rc == GB_OK) {
        h5_msg m;
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, h5_last_error(&m));
    }
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    if (rc == GB_OK && (!im.kept || im.size < (size_t)image_size))
        rc = gb_error_set(GB_EIO, "cannot write '%s': the HDF5 file image was not handed back", path);
    if (rc == GB_OK && fwrite(im.buf, 1, (size_t)image_size, gb_atomic_stream(af)) != (size_t)image_size)
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    if (im.kept)
        free(im.buf);
    if (rc != GB_OK) {
        gb_atomic_abort(af);
        return rc;
    }
    return gb_atomic_commit(af);
}

/* ---- the appending writer (gb_recording_writer_* for HDF5, gearbench/recording.h) ----
 * The layout of write_hdf5 (create_layout, create_channel: the same datasets, chunks
 * and filters, so the file reads back to the same bits), written to the temporary
 * file through HDF5's sec2 driver as the samples come: each channel gathers one chunk
 * and writes it whole (a chunk is compressed once, never read back). The metadata goes
 * last, then the rename. What it holds: one chunk per channel (512 KiB of doubles). */
typedef struct app_chan {
    hid_t dset;
    size_t length, written, chunk, held;
    double *buf;                 /* [chunk] */
} app_chan;

struct gb_io_hdf5_writer {
    gb_atomic_file *af;
    char *path;
    hid_t file, group;
    int float32, level;
    size_t n, cap;
    app_chan *ch;
    int appending;               /* an append came: no more channels */
};

static void writer_close_h5(gb_io_hdf5_writer *w)
{
    gb_io_hdf5_lock();
    for (size_t i = 0; i < w->n; i++)
        if (w->ch[i].dset >= 0)
            H5Dclose(w->ch[i].dset);
    if (w->group >= 0)
        H5Gclose(w->group);
    w->group = -1;
    if (w->file >= 0)
        H5Fclose(w->file);
    w->file = -1;
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    for (size_t i = 0; i < w->n; i++) {
        w->ch[i].dset = -1;
        free(w->ch[i].buf);
        w->ch[i].buf = NULL;
    }
}

void gb_io_hdf5_writer_abort(gb_io_hdf5_writer *w)
{
    if (w == NULL)
        return;
    writer_close_h5(w);
    gb_atomic_abort(w->af);
    free(w->ch);
    free(w->path);
    free(w);
}

gb_io_hdf5_writer *gb_io_hdf5_writer_create(const char *path, const gb_write_options *opt)
{
    const gb_write_options o = *opt;
    gb_io_hdf5_writer *w = calloc(1, sizeof *w);
    if (w == NULL || (w->path = strdup(path)) == NULL) {
        free(w);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    w->file = w->group = -1;
    w->float32 = o.float32;
    w->level = o.deflate_level;
    if ((w->af = gb_atomic_open(path)) == NULL) {
        free(w->path);
        free(w);
        return NULL;
    }
    int rc = GB_OK;
    gb_io_hdf5_lock();
    hid_t fapl = gb_io_hdf5_fapl_create(), fcpl = gb_io_hdf5_fcpl_create();
    if (fapl < 0 || fcpl < 0)
        rc = gb_error_set(GB_ENOMEM, "cannot set up the HDF5 writer for '%s'", path);
    w->file = rc == GB_OK ? H5Fcreate(gb_atomic_temp_path(w->af), H5F_ACC_TRUNC, fcpl, fapl) : -1;
    if (rc == GB_OK && w->file < 0) {
        /* HDF5 opening the temporary file (cannot create) or its first write into it
         * (an I/O error: a full disk) */
        h5_msg m;
        const char *why = h5_last_error(&m);
        rc = m.write_failed ? gb_error_set(GB_EIO, "cannot write '%s': %s", path, why)
                            : gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, why);
    }
    /* closed after the error stack was read: every HDF5 call clears it */
    if (fcpl >= 0)
        H5Pclose(fcpl);
    if (fapl >= 0)
        H5Pclose(fapl);
    if (rc == GB_OK && (w->group = create_layout(w->file, path)) < 0)
        rc = gb_error_code();
    gb_io_hdf5_unlock();
    if (rc != GB_OK) {
        gb_io_hdf5_writer_abort(w);
        return NULL;
    }
    return w;
}

int gb_io_hdf5_writer_add(gb_io_hdf5_writer *w, const char *name, const char *unit,
                            double sample_rate, int ppr, size_t length)
{
    if (w->appending)
        return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' added after the samples "
                            "began", w->path, name);
    const gb_channel probe = { .name = name != NULL ? name : "", .unit = unit != NULL ? unit : "",
                               .sample_rate = sample_rate, .ppr = ppr };
    int crc = check_channel(&probe, w->path);
    if (crc != GB_OK)
        return crc;
    if (w->n == w->cap) {
        size_t cap = w->cap ? 2 * w->cap : 16;
        app_chan *p = realloc(w->ch, cap * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        w->ch = p;
        w->cap = cap;
    }
    app_chan *c = &w->ch[w->n];
    *c = (app_chan){ .dset = -1, .length = length,
                     .chunk = length < CHUNK_SAMPLES ? length : CHUNK_SAMPLES };
    if (c->chunk > 0 && (c->buf = malloc(c->chunk * sizeof *c->buf)) == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    const gb_channel info = { .name = name, .unit = unit != NULL ? unit : "", .sample_rate = sample_rate,
                              .length = length, .ppr = ppr };
    gb_io_hdf5_lock();
    c->dset = create_channel(w->group, &info, w->float32, w->level, w->path);
    gb_io_hdf5_unlock();
    if (c->dset < 0) {
        free(c->buf);
        return gb_error_code();
    }
    w->n++;
    return GB_OK;
}

/* the held samples to the file: a whole chunk (or the channel's last one) */
static int writer_flush(gb_io_hdf5_writer *w, app_chan *c)
{
    hsize_t off[1] = { c->written }, cnt[1] = { c->held };
    gb_io_hdf5_lock();
    hid_t fspace = H5Dget_space(c->dset), mspace = H5Screate_simple(1, cnt, NULL);
    int ok = fspace >= 0 && mspace >= 0 &&
             H5Sselect_hyperslab(fspace, H5S_SELECT_SET, off, NULL, cnt, NULL) >= 0 &&
             H5Dwrite(c->dset, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, c->buf) >= 0;
    int rc = GB_OK;
    if (!ok) {
        h5_msg m;
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", w->path, h5_last_error(&m));
    }
    if (fspace >= 0)
        H5Sclose(fspace);
    if (mspace >= 0)
        H5Sclose(mspace);
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    if (rc == GB_OK) {
        c->written += c->held;
        c->held = 0;
    }
    return rc;
}

int gb_io_hdf5_writer_append(gb_io_hdf5_writer *w, size_t i, const double *x, size_t n)
{
    if (i >= w->n)
        return gb_error_set(GB_EINVAL, "cannot write '%s': no channel %zu (%zu added)", w->path, i, w->n);
    app_chan *c = &w->ch[i];
    if (n > c->length - c->written - c->held)
        return gb_error_set(GB_EINVAL, "cannot write '%s': %zu more samples for a channel of %zu "
                            "(%zu given)", w->path, n, c->length, c->written + c->held);
    w->appending = 1;
    while (n > 0) {
        size_t m = c->chunk - c->held < n ? c->chunk - c->held : n;
        memcpy(c->buf + c->held, x, m * sizeof *x);
        c->held += m;
        x += m;
        n -= m;
        if (c->held == c->chunk || c->written + c->held == c->length) {
            int rc = writer_flush(w, c);
            if (rc != GB_OK)
                return rc;
        }
    }
    return GB_OK;
}

int gb_io_hdf5_writer_finish(gb_io_hdf5_writer *w, const gb_recording *meta)
{
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < w->n; i++)
        if (w->ch[i].written + w->ch[i].held != w->ch[i].length) {
            char name[256] = "";
            gb_io_hdf5_lock();
            H5Iget_name(w->ch[i].dset, name, sizeof name);
            gb_io_hdf5_unlock();
            rc = gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' got %zu of its %zu samples",
                              w->path, strrchr(name, '/') ? strrchr(name, '/') + 1 : name,
                              w->ch[i].written + w->ch[i].held, w->ch[i].length);
        }
    for (size_t i = 0; rc == GB_OK && meta != NULL && i < gb_recording_meta_count(meta); i++)
        if (strcmp(gb_recording_meta_key(meta, i, NULL), ".") == 0)
            rc = gb_error_set(GB_EINVAL, "cannot write '%s': metadata key '.' is not valid", w->path);
    if (rc == GB_OK && meta != NULL) {
        gb_io_hdf5_lock();
        rc = write_meta(w->file, meta, w->path);
        gb_io_hdf5_unlock();
    }
    if (rc == GB_OK) {
        gb_io_hdf5_lock();
        /* closing a dataset writes what its chunk cache holds: a refused write (a full
         * disk) is reported there, and only there */
        int closed = 1;
        for (size_t i = 0; i < w->n; i++) {
            if (H5Dclose(w->ch[i].dset) < 0)
                closed = 0;
            w->ch[i].dset = -1;
        }
        if (H5Gclose(w->group) < 0)
            closed = 0;
        w->group = -1;
        if (!closed) {
            h5_msg m;
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", w->path, h5_last_error(&m));
        }
        if (H5Fflush(w->file, H5F_SCOPE_LOCAL) < 0 && rc == GB_OK) {
            h5_msg m;
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", w->path, h5_last_error(&m));
        }
        if (H5Fclose(w->file) < 0 && rc == GB_OK) {
            h5_msg m;
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", w->path, h5_last_error(&m));
        }
        w->file = -1;
        H5Eclear2(H5E_DEFAULT);
        gb_io_hdf5_unlock();
    }
    if (rc != GB_OK) {
        gb_io_hdf5_writer_abort(w);
        return rc;
    }
    rc = gb_atomic_commit(w->af);
    w->af = NULL;
    for (size_t i = 0; i < w->n; i++)
        free(w->ch[i].buf);
    free(w->ch);
    free(w->path);
    free(w);
    return rc;
}

/* ---- the driver ---- */

static int probe_hdf5(const gb_io_probe *p)
{
    static const unsigned char sig[8] = { 0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n' };
    if (p->n >= 8 && memcmp(p->head, sig, 8) == 0)
        return 1;
    FILE *fp = fopen(p->path, "rb");
    if (fp == NULL)
        return 0;
    int found = 0;
    /* HDF5 looks for the superblock at 0 and at every power of two from 512 on (a
     * user block may precede it). */
    for (off_t off = 512; !found && off + 8 <= p->size; off *= 2) {
        unsigned char buf[8];
        if (fseeko(fp, off, SEEK_SET) != 0 || fread(buf, 1, 8, fp) != 8)
            break;
        found = memcmp(buf, sig, 8) == 0;
        if (off > (off_t)1 << 60)
            break;
    }
    fclose(fp);
    return found;
}

typedef struct h5_reader {
    gb_io_reader base;
    gb_h5_stream *s;
} h5_reader;

static void h5r_close(gb_io_reader *r)
{
    h5_reader *h = (h5_reader *)r;
    gb_io_hdf5_stream_close(h->s);
    free(h->base.ch);
    free(h);
}

static int h5r_read(gb_io_reader *r, size_t i, size_t o, double *out, size_t len)
{
    return gb_io_hdf5_stream_read(((h5_reader *)r)->s, i, o, out, len);
}

static int h5r_load(gb_io_reader *r, size_t i, double **data)
{
    return gb_io_hdf5_stream_load(((h5_reader *)r)->s, i, data);
}

static int h5r_meta(gb_io_reader *r, gb_recording *rec)
{
    gb_io_hdf5_lock();
    int rc = h5_say_checksum(read_meta(&((h5_reader *)r)->s->r, rec));
    gb_io_hdf5_unlock();
    return rc;
}

static int h5r_check(gb_io_reader *r);

static const gb_io_reader_ops h5r_ops = {
    .close = h5r_close, .read = h5r_read, .load = h5r_load, .meta = h5r_meta, .check = h5r_check
};

/* Walk the dataset's chunk index (a B-tree or array lookup each), so that a corrupt
 * index crashes the isolated check (src/io/isolate.c) rather than the process, and
 * judge what it says: no more chunks than the extent has room for, each at a chunk
 * boundary inside the extent, its bytes inside the file and no more than deflate
 * could have made of a chunk. A chunk never written is no fault (its fill value is
 * read). */
static int walk_chunks(const reader *r, const h5_chan *c)
{
    hid_t dcpl = H5Dget_create_plist(c->dset);
    hsize_t dim[1] = { 0 };
    int chunked = dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_chunk(dcpl, 1, dim) == 1 &&
                  dim[0] > 0;
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (!chunked || c->info.length == 0)
        return GB_OK;
    const hsize_t room = ((hsize_t)c->info.length + dim[0] - 1) / dim[0];
    const hsize_t most = dim[0] * 16 + 1024;   /* elements of <= 16 bytes, deflate's worst case */
#if H5_VERSION_GE(1, 10, 5)
    hid_t space = H5Dget_space(c->dset);
    hsize_t nchunks = 0;
    if (space < 0 || H5Dget_num_chunks(c->dset, space, &nchunks) < 0) {
        if (space >= 0)
            H5Sclose(space);
        return gb_error_set(GB_EDATA, "'%s': cannot read the chunk index of channel '%s'", r->path, c->info.name);
    }
    int rc = nchunks <= room ? GB_OK
                             : gb_error_set(GB_EDATA, "'%s': channel '%s' has %llu chunks where its %zu samples "
                                            "fill %llu", r->path, c->info.name, (unsigned long long)nchunks,
                                            c->info.length, (unsigned long long)room);
    for (hsize_t i = 0; rc == GB_OK && i < nchunks; i++) {
        hsize_t off[1] = { 0 }, size = 0;
        haddr_t addr = HADDR_UNDEF;
        unsigned mask = 0;
        if (H5Dget_chunk_info(c->dset, space, i, off, &mask, &addr, &size) < 0)
            rc = gb_error_set(GB_EDATA, "'%s': cannot read chunk %llu of channel '%s'", r->path,
                              (unsigned long long)i, c->info.name);
        else if (off[0] % dim[0] != 0 || off[0] >= (hsize_t)c->info.length || size > most ||
                 addr == HADDR_UNDEF || addr > (haddr_t)r->file_size || size > (hsize_t)r->file_size - addr)
            rc = gb_error_set(GB_EDATA, "'%s': channel '%s': its chunk index is corrupt (chunk %llu: "
                              "sample %llu, %llu bytes at byte %llu of %lld)", r->path, c->info.name,
                              (unsigned long long)i, (unsigned long long)off[0], (unsigned long long)size,
                              (unsigned long long)addr, (long long)r->file_size);
    }
    H5Sclose(space);
    return rc;
#else
    for (hsize_t k = 0; k < room; k++) {
        hsize_t offset[1] = { k * dim[0] }, bytes = 0;
        H5Dget_chunk_storage_size(c->dset, offset, &bytes);
    }
    H5Eclear2(H5E_DEFAULT);
    (void)most;
    return GB_OK;
#endif
}

static int h5r_check(gb_io_reader *r)
{
    gb_h5_stream *s = ((h5_reader *)r)->s;
    gb_io_hdf5_lock();
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < s->n_ch; i++)
        rc = walk_chunks(&s->r, &s->ch[i]);
    rc = h5_say_checksum(rc);
    gb_io_hdf5_unlock();
    return rc;
}

static gb_io_reader *open_hdf5(const char *path, off_t size, const gb_read_options *opt)
{
    gb_h5_stream *s = gb_io_hdf5_stream_open(path, size, opt);
    if (s == NULL)
        return NULL;
    const size_t n = gb_io_hdf5_stream_count(s);
    h5_reader *h = calloc(1, sizeof *h);
    gb_channel *ch = calloc(n ? n : 1, sizeof *ch);
    if (h == NULL || ch == NULL) {
        free(h);
        free(ch);
        gb_io_hdf5_stream_close(s);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < n; i++)
        ch[i] = *gb_io_hdf5_stream_info(s, i);
    h->base = (gb_io_reader){ .ops = &h5r_ops, .n = n, .ch = ch };
    h->s = s;
    return &h->base;
}

static int write_driver(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    return write_hdf5(rec, path, opt->float32, opt->deflate_level);
}

const gb_io_driver gb_io_driver_hdf5 = {
    .name = "hdf5",
    .format = GB_FORMAT_HDF5,
    .what = "HDF5 gearbench-recording",
    .probe = probe_hdf5,
    .open = open_hdf5,
    .isolate = 1,
    .write = write_driver,
    .extensions = NULL,
};
