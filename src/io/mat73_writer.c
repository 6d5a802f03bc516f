/* src/io/mat73_writer.c — MAT v7.3 written a block at a time (gb_io_mat73_columns,
 * column_writer.h; docs/io.md "MAT files", the writer). A v7.3 file is an HDF5 file with
 * a 512-byte user block whose first 128 bytes are MATLAB's header (116 bytes of text,
 * 8 of subsystem offset, version 0x0200, endian "IM"), and one dataset or group per
 * variable with a MATLAB_class attribute and the MATLAB dimensions reversed. The
 * variables are libmatio's for the same recording (as mat_writer.c's v5): "channels",
 * "fs" (one rate) and per channel its n x 1 vector (double or single), NAME_fs,
 * NAME_unit (char, stored as uint16 with MATLAB_int_decode 2), NAME_ppr, then the
 * struct "meta" (a group with MATLAB_fields).
 *
 * What differs from libmatio: each channel is chunked (1 x 65536) and written a chunk
 * at a time as its samples come, each chunk shuffled and deflated (unless --deflate 0)
 * and Fletcher-32 checksummed (hdf5_pieces.h: our HDF5 writer's dataset properties);
 * the small variables are compact (their bytes inside the object header, which carries
 * a checksum); the file's format is bounded to HDF5 1.8 objects (superblock 2, object
 * headers 2: checksummed metadata MATLAB R2016b+ reads; docs/io.md). What it holds: one
 * chunk per channel. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "column_writer.h"
#include "hdf5_pieces.h"
#include "mat73.h"
#include "recording_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

enum { MAT73_CHUNK = 65536, MAT73_USERBLOCK = 512 };

typedef struct m73_chan {
    hid_t dset;
    size_t length, written, chunk, held;
    double *buf;                 /* [chunk] */
} m73_chan;

typedef struct m73 {
    gb_atomic_file *af;
    const char *path;            /* the caller's (valid until finish or abort) */
    const gb_channel *ch;
    size_t n;
    hid_t file;
    int float32, level, one_rate;
    m73_chan *c;
} m73;

static int h5_fail(const m73 *w, const char *what)
{
    char msg[256];
    int write_failed = 0;
    gb_io_hdf5_last_error(msg, sizeof msg, &write_failed);
    H5Eclear2(H5E_DEFAULT);
    return gb_error_set(GB_EIO, "cannot write '%s': %s%s%s", w->path, what, msg[0] ? ": " : "", msg);
}

/* MATLAB_class, as libmatio writes it: a scalar fixed-length ASCII string, NUL-terminated. */
static int class_attr(hid_t obj, const char *cls)
{
    hid_t type = H5Tcopy(H5T_C_S1), space = H5Screate(H5S_SCALAR);
    int ok = type >= 0 && space >= 0 && H5Tset_size(type, strlen(cls)) >= 0;
    hid_t a = ok ? H5Acreate2(obj, "MATLAB_class", type, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
    ok = a >= 0 && H5Awrite(a, type, cls) >= 0;
    if (a >= 0) H5Aclose(a);
    if (space >= 0) H5Sclose(space);
    if (type >= 0) H5Tclose(type);
    return ok;
}

static int int_attr(hid_t obj, const char *name, int v)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = space >= 0 ? H5Acreate2(obj, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
    int ok = a >= 0 && H5Awrite(a, H5T_NATIVE_INT, &v) >= 0;
    if (a >= 0) H5Aclose(a);
    if (space >= 0) H5Sclose(space);
    return ok;
}

/* A small variable (MATLAB d0 x d1, HDF5 dims reversed), compact: its bytes in the
 * object header, under its checksum. data: d0*d1 elements of mem_type, column-major. */
static int small_var(const m73 *w, hid_t where, const char *name, const char *cls, hid_t file_type,
                     hid_t mem_type, size_t d0, size_t d1, const void *data)
{
    hsize_t dims[2] = { d1, d0 };
    hid_t space = H5Screate_simple(2, dims, NULL);
    hid_t dcpl = gb_io_hdf5_dcpl_chunks(0, NULL, 0);
    int ok = space >= 0 && dcpl >= 0 && H5Pset_layout(dcpl, H5D_COMPACT) >= 0;
    hid_t d = ok ? H5Dcreate2(where, name, file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT) : -1;
    ok = d >= 0 && H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0 && class_attr(d, cls) &&
         (strcmp(cls, "char") != 0 || int_attr(d, "MATLAB_int_decode", 2));
    if (d >= 0) H5Dclose(d);
    if (dcpl >= 0) H5Pclose(dcpl);
    if (space >= 0) H5Sclose(space);
    return ok ? GB_OK : h5_fail(w, name);
}

static int scalar_var(const m73 *w, hid_t where, const char *name, double x)
{
    return small_var(w, where, name, "double", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, 1, &x);
}

/* a 1 x len char row (bytes as UTF-16 code units: our names and units are ASCII or
 * UTF-8, whose bytes above 127 become one unit each, as libmatio writes UTF-8) */
static int string_var(const m73 *w, hid_t where, const char *name, const char *s)
{
    size_t len = strlen(s);
    uint16_t *u = malloc((len ? len : 1) * sizeof *u);
    if (u == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < len; i++)
        u[i] = (unsigned char)s[i];
    int rc;
    if (len == 0) {
        /* MATLAB's empty array: its dimensions (1 x 0) as the data, MATLAB_empty 1 */
        static const uint64_t empty_dims[2] = { 1, 0 };
        hsize_t dims[1] = { 2 };
        hid_t space = H5Screate_simple(1, dims, NULL);
        hid_t dcpl = gb_io_hdf5_dcpl_chunks(0, NULL, 0);
        int ok = space >= 0 && dcpl >= 0 && H5Pset_layout(dcpl, H5D_COMPACT) >= 0;
        hid_t d = ok ? H5Dcreate2(where, name, H5T_STD_U64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT) : -1;
        ok = d >= 0 && H5Dwrite(d, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, empty_dims) >= 0 &&
             class_attr(d, "char") && int_attr(d, "MATLAB_int_decode", 2) && int_attr(d, "MATLAB_empty", 1);
        if (d >= 0) H5Dclose(d);
        if (dcpl >= 0) H5Pclose(dcpl);
        if (space >= 0) H5Sclose(space);
        rc = ok ? GB_OK : h5_fail(w, name);
    } else {
        rc = small_var(w, where, name, "char", H5T_STD_U16LE, H5T_NATIVE_UINT16, 1, len, u);
    }
    free(u);
    return rc;
}

static void close_all(m73 *w)
{
    gb_io_hdf5_lock();
    for (size_t i = 0; w->c != NULL && i < w->n; i++)
        if (w->c[i].dset >= 0)
            H5Dclose(w->c[i].dset);
    if (w->file >= 0)
        H5Fclose(w->file);
    w->file = -1;
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    for (size_t i = 0; w->c != NULL && i < w->n; i++) {
        w->c[i].dset = -1;
        free(w->c[i].buf);
        w->c[i].buf = NULL;
    }
}

static void m73_abort(void *ctx)
{
    m73 *w = ctx;
    if (w == NULL)
        return;
    close_all(w);
    gb_atomic_abort(w->af);
    free(w->c);
    free(w);
}

/* the variables before the channels' samples: channels, fs, and per channel its
 * dataset (no samples yet), NAME_fs, NAME_unit, NAME_ppr. Locked. */
static int lay_out(m73 *w)
{
    size_t width = 0;
    for (size_t i = 0; i < w->n; i++) {
        size_t l = strlen(w->ch[i].name);
        width = l > width ? l : width;
    }
    uint16_t *list = malloc(w->n * width * sizeof *list);
    if (list == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < w->n; i++)
        for (size_t j = 0; j < width; j++)   /* n x width, column-major */
            list[i + j * w->n] = (uint16_t)(j < strlen(w->ch[i].name) ? (unsigned char)w->ch[i].name[j] : ' ');
    int rc = small_var(w, w->file, "channels", "char", H5T_STD_U16LE, H5T_NATIVE_UINT16, w->n, width, list);
    free(list);
    if (rc == GB_OK && w->one_rate)
        rc = scalar_var(w, w->file, "fs", w->ch[0].sample_rate);
    for (size_t i = 0; rc == GB_OK && i < w->n; i++) {
        const gb_channel *c = &w->ch[i];
        m73_chan *mc = &w->c[i];
        hsize_t dims[2] = { 1, c->length }, chunk[2] = { 1, mc->chunk };
        hid_t space = H5Screate_simple(2, dims, NULL);
        hid_t dcpl = gb_io_hdf5_dcpl_chunks(2, chunk, w->level);
        int ok = space >= 0 && dcpl >= 0 && H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER) >= 0;
        mc->dset = ok ? H5Dcreate2(w->file, c->name, w->float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE, space,
                                   H5P_DEFAULT, dcpl, H5P_DEFAULT) : -1;
        ok = mc->dset >= 0 && class_attr(mc->dset, w->float32 ? "single" : "double");
        if (dcpl >= 0) H5Pclose(dcpl);
        if (space >= 0) H5Sclose(space);
        if (!ok)
            return h5_fail(w, c->name);
        char key[80];
        if (!w->one_rate) {
            snprintf(key, sizeof key, "%s_fs", c->name);
            rc = scalar_var(w, w->file, key, c->sample_rate);
        }
        if (rc == GB_OK && c->unit[0] != '\0') {
            snprintf(key, sizeof key, "%s_unit", c->name);
            rc = string_var(w, w->file, key, c->unit);
        }
        if (rc == GB_OK && c->ppr > 0) {
            snprintf(key, sizeof key, "%s_ppr", c->name);
            rc = scalar_var(w, w->file, key, (double)c->ppr);
        }
    }
    return rc;
}

static int m73_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch, size_t n)
{
    *ctx = NULL;
    /* the names were checked by the caller (gb_io_mat_check_names, column_writer.h) */
    int one_rate;
    int rc = gb_io_mat_check_vectors(ch, n, path, &one_rate);
    if (rc != GB_OK)
        return rc;
    m73 *w = calloc(1, sizeof *w);
    m73_chan *c = calloc(n, sizeof *c);
    if (w == NULL || c == NULL) {
        free(w);
        free(c);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    *w = (m73){ .path = path, .ch = ch, .n = n, .file = -1, .float32 = opt->float32,
                .level = opt->deflate_level, .one_rate = one_rate, .c = c };
    for (size_t i = 0; i < n; i++) {
        c[i] = (m73_chan){ .dset = -1, .length = ch[i].length,
                           .chunk = ch[i].length < MAT73_CHUNK ? ch[i].length : MAT73_CHUNK };
        if ((c[i].buf = malloc(c[i].chunk * sizeof *c[i].buf)) == NULL) {
            m73_abort(w);
            return gb_error_set(GB_ENOMEM, "out of memory");
        }
    }
    if ((w->af = gb_atomic_open(path)) == NULL) {
        rc = gb_error_code();
        m73_abort(w);
        return rc;
    }
    gb_io_hdf5_lock();
    hid_t fapl = gb_io_hdf5_fapl_bounds(H5F_LIBVER_V18, H5F_LIBVER_V18);
    hid_t fcpl = gb_io_hdf5_fcpl_userblock(MAT73_USERBLOCK);
    if (fapl < 0 || fcpl < 0)
        rc = gb_error_set(GB_ENOMEM, "cannot set up the MAT v7.3 writer for '%s'", path);
    w->file = rc == GB_OK ? H5Fcreate(gb_atomic_temp_path(w->af), H5F_ACC_TRUNC, fcpl, fapl) : -1;
    if (rc == GB_OK && w->file < 0) {
        char msg[256];
        int write_failed = 0;
        gb_io_hdf5_last_error(msg, sizeof msg, &write_failed);
        rc = write_failed ? gb_error_set(GB_EIO, "cannot write '%s': %s", path, msg)
                          : gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, msg);
    }
    if (fcpl >= 0) H5Pclose(fcpl);
    if (fapl >= 0) H5Pclose(fapl);
    if (rc == GB_OK)
        rc = lay_out(w);
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    if (rc != GB_OK) {
        m73_abort(w);
        return rc;
    }
    *ctx = w;
    return GB_OK;
}

/* the held samples of channel i to the file: a whole chunk, or the channel's last */
static int flush_chan(m73 *w, m73_chan *c)
{
    hsize_t off[2] = { 0, c->written }, cnt[2] = { 1, c->held };
    gb_io_hdf5_lock();
    hid_t fspace = H5Dget_space(c->dset), mspace = H5Screate_simple(2, cnt, NULL);
    int ok = fspace >= 0 && mspace >= 0 && H5Sselect_hyperslab(fspace, H5S_SELECT_SET, off, NULL, cnt, NULL) >= 0 &&
             H5Dwrite(c->dset, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, c->buf) >= 0;
    int rc = ok ? GB_OK : h5_fail(w, "a channel's samples");
    if (fspace >= 0) H5Sclose(fspace);
    if (mspace >= 0) H5Sclose(mspace);
    gb_io_hdf5_unlock();
    if (rc == GB_OK) {
        c->written += c->held;
        c->held = 0;
    }
    return rc;
}

static int m73_append(void *ctx, size_t i, const double *x, size_t n)
{
    m73 *w = ctx;
    m73_chan *c = &w->c[i];
    while (n > 0) {
        size_t m = c->chunk - c->held < n ? c->chunk - c->held : n;
        memcpy(c->buf + c->held, x, m * sizeof *x);
        c->held += m;
        x += m;
        n -= m;
        if (c->held == c->chunk || c->written + c->held == c->length) {
            int rc = flush_chan(w, c);
            if (rc != GB_OK)
                return rc;
        }
    }
    return GB_OK;
}

/* "meta": a 1 x 1 struct, a group with MATLAB_class "struct" and MATLAB_fields (each
 * field name a variable-length sequence of chars, as libmatio and MATLAB write it),
 * one variable per field. Locked. */
static int write_meta(m73 *w, const gb_recording *meta)
{
    const size_t nm = gb_recording_meta_count(meta);
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    int ok = gcpl >= 0 && H5Pset_obj_track_times(gcpl, 0) >= 0;
    hid_t g = ok ? H5Gcreate2(w->file, "meta", H5P_DEFAULT, gcpl, H5P_DEFAULT) : -1;
    if (gcpl >= 0) H5Pclose(gcpl);
    if (g < 0 || !class_attr(g, "struct")) {
        if (g >= 0) H5Gclose(g);
        return h5_fail(w, "meta");
    }
    hvl_t *names = calloc(nm, sizeof *names);
    if (names == NULL) {
        H5Gclose(g);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < nm; i++) {
        const char *key = gb_recording_meta_key(meta, i, NULL);
        names[i].len = strlen(key);
        names[i].p = (void *)key;
    }
    hsize_t dims[1] = { nm };
    hid_t vt = H5Tvlen_create(H5T_C_S1), space = H5Screate_simple(1, dims, NULL);
    hid_t a = vt >= 0 && space >= 0 ? H5Acreate2(g, "MATLAB_fields", vt, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
    ok = a >= 0 && H5Awrite(a, vt, names) >= 0;
    if (a >= 0) H5Aclose(a);
    if (space >= 0) H5Sclose(space);
    if (vt >= 0) H5Tclose(vt);
    free(names);
    int rc = ok ? GB_OK : h5_fail(w, "meta's field names");
    for (size_t i = 0; rc == GB_OK && i < nm; i++) {
        int is_number;
        const char *key = gb_recording_meta_key(meta, i, &is_number);
        if (is_number) {
            double x;
            gb_recording_get_meta_number(meta, key, &x);
            rc = scalar_var(w, g, key, x);
        } else {
            const char *s;
            gb_recording_get_meta_string(meta, key, &s);
            rc = string_var(w, g, key, s);
        }
    }
    if (H5Gclose(g) < 0 && rc == GB_OK)
        rc = h5_fail(w, "meta");
    return rc;
}

/* MATLAB's 128-byte header at the start of the user block, as libmatio writes it */
static int write_header(const m73 *w)
{
    char head[128];
    memset(head, ' ', sizeof head);
    time_t t = time(NULL);
    struct tm tm;
    char when[32] = "";
    if (gmtime_r(&t, &tm) != NULL)
        strftime(when, sizeof when, "%a %b %d %H:%M:%S %Y", &tm);
    int k = snprintf(head, 116, GB_IO_MAT73_PREFIX ", Created on: %s HDF5 schema 1.00 .",
                     when);
    if (k < 0)
        k = 0;
    if (k < 116)
        head[k] = '\0';   /* libmatio: the text NUL-terminated, then spaces */
    for (int i = k + 1; i < 116; i++)
        head[i] = ' ';
    /* bytes 116..123: subsystem offset (spaces, as libmatio), 124..125: version 0x0200,
     * 126..127: "IM" (little-endian writer) */
    head[124] = 0x00;
    head[125] = 0x02;
    head[126] = 'I';
    head[127] = 'M';
    int fd = open(gb_atomic_temp_path(w->af), O_WRONLY);
    if (fd < 0)
        return gb_error_set(GB_EIO, "cannot write '%s': %s", w->path, strerror(errno));
    ssize_t put = pwrite(fd, head, sizeof head, 0);
    int err = put == (ssize_t)sizeof head ? 0 : put < 0 ? errno : EIO;
    if (close(fd) != 0 && err == 0)
        err = errno;
    return err ? gb_error_set(GB_EIO, "cannot write '%s': %s", w->path, strerror(err)) : GB_OK;
}

static int m73_finish(void *ctx, const gb_recording *meta)
{
    m73 *w = ctx;
    int rc = GB_OK;   /* meta's keys were checked by the caller */
    gb_io_hdf5_lock();
    if (rc == GB_OK && meta != NULL && gb_recording_meta_count(meta) > 0)
        rc = write_meta(w, meta);
    if (rc == GB_OK) {
        /* closing a dataset writes what its chunk cache holds: a refused write (a
         * full disk) is reported there */
        int closed = 1;
        for (size_t i = 0; i < w->n; i++) {
            if (H5Dclose(w->c[i].dset) < 0)
                closed = 0;
            w->c[i].dset = -1;
        }
        if (!closed)
            rc = h5_fail(w, "a channel");
        if (rc == GB_OK && H5Fclose(w->file) < 0)
            rc = h5_fail(w, "closing");
        w->file = -1;
    }
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    if (rc == GB_OK)
        rc = write_header(w);
    if (rc != GB_OK) {
        m73_abort(w);
        return rc;
    }
    rc = gb_atomic_commit(w->af);
    w->af = NULL;
    for (size_t i = 0; i < w->n; i++)
        free(w->c[i].buf);
    free(w->c);
    free(w);
    return rc;
}

const gb_io_column_format gb_io_mat73_columns = {
    .begin = m73_begin,
    .append = m73_append,
    .finish = m73_finish,
    .abort = m73_abort,
};

/* ---- the reader's check of a file written here (mat73.h) ---- */

typedef struct m73_walk {
    const char *path;
    off_t size;
    size_t count;
    int rc;
    haddr_t *addr;               /* every chunk's address so far: no two the same */
    size_t n_addr, cap_addr;
} m73_walk;

static int note_addr(m73_walk *wk, haddr_t a)
{
    for (size_t i = 0; i < wk->n_addr; i++)
        if (wk->addr[i] == a)
            return 0;
    if (wk->n_addr == wk->cap_addr) {
        size_t c = wk->cap_addr ? 2 * wk->cap_addr : 64;
        haddr_t *p = realloc(wk->addr, c * sizeof *p);
        if (p == NULL)
            return 0;
        wk->addr = p;
        wk->cap_addr = c;
    }
    wk->addr[wk->n_addr++] = a;
    return 1;
}

/* MATLAB_fields of struct g: exactly its links' names, each once (libmatio reads the
 * fields it names and drops the rest) */
static int check_fields(m73_walk *wk, hid_t g, const char *name)
{
    H5G_info_t gi;
    hid_t a = H5Aexists(g, "MATLAB_fields") > 0 ? H5Aopen(g, "MATLAB_fields", H5P_DEFAULT) : -1;
    hid_t space = a >= 0 ? H5Aget_space(a) : -1;
    hssize_t n = space >= 0 ? H5Sget_simple_extent_npoints(space) : -1;
    int ok = a >= 0 && n >= 0 && H5Gget_info(g, &gi) >= 0 && (hsize_t)n == gi.nlinks && n <= 100000;
    hid_t vt = ok ? H5Tvlen_create(H5T_C_S1) : -1;
    hvl_t *v = ok ? calloc((size_t)n + 1, sizeof *v) : NULL;
    ok = ok && vt >= 0 && v != NULL && H5Aread(a, vt, v) >= 0;
    for (hssize_t i = 0; ok && i < n; i++) {
        char field[64];
        ok = v[i].len > 0 && v[i].len < sizeof field && v[i].p != NULL;
        if (ok) {
            memcpy(field, v[i].p, v[i].len);
            field[v[i].len] = '\0';
            ok = strlen(field) == v[i].len && H5Lexists(g, field, H5P_DEFAULT) > 0;
        }
        for (hssize_t j = 0; ok && j < i; j++)
            ok = v[j].len != v[i].len || memcmp(v[j].p, v[i].p, v[i].len) != 0;
    }
    if (v != NULL && space >= 0 && vt >= 0 && ok)
        H5Dvlen_reclaim(vt, space, H5P_DEFAULT, v);
    free(v);
    if (vt >= 0) H5Tclose(vt);
    if (space >= 0) H5Sclose(space);
    if (a >= 0) H5Aclose(a);
    return ok ? GB_OK : gb_error_set(GB_EDATA, "'%s' is corrupt: the field names of struct '%s' are not its "
                                     "fields", wk->path, name);
}

/* a chunked vector's index: every chunk of its extent present (none is ever skipped
 * here), each at its own chunk boundary, inside the file */
static int walk_vector(m73_walk *wk, hid_t d, const char *name)
{
    hid_t dcpl = H5Dget_create_plist(d), space = H5Dget_space(d);
    hsize_t dims[2] = { 0, 0 }, chunk[2] = { 0, 0 }, nchunks = 0;
    int ok = dcpl >= 0 && space >= 0 && H5Sget_simple_extent_dims(space, dims, NULL) == 2 && dims[0] == 1 &&
             H5Pget_chunk(dcpl, 2, chunk) == 2 && chunk[0] == 1 && chunk[1] > 0 &&
             H5Pget_nfilters(dcpl) >= 1 && H5Dget_num_chunks(d, space, &nchunks) >= 0;
    const hsize_t want = ok ? (dims[1] + chunk[1] - 1) / chunk[1] : 0;
    ok = ok && nchunks == want;
    for (hsize_t k = 0; ok && k < nchunks; k++) {
        hsize_t off[2] = { 0, 0 }, bytes = 0;
        haddr_t addr = HADDR_UNDEF;
        unsigned mask = 0;
        ok = H5Dget_chunk_info(d, space, k, off, &mask, &addr, &bytes) >= 0 && off[0] == 0 &&
             off[1] == k * chunk[1] && mask == 0 && addr != HADDR_UNDEF && addr <= (haddr_t)wk->size &&
             bytes <= (hsize_t)wk->size - addr && note_addr(wk, addr);
        /* the lookup a read makes (the whole key, with the element "dimension" HDF5
         * adds, which the walk above does not compare) finds the same chunk */
        hsize_t at[2] = { 0, k * chunk[1] }, bytes2 = 0;
        ok = ok && H5Dget_chunk_storage_size(d, at, &bytes2) >= 0 && bytes2 == bytes;
    }
    if (dcpl >= 0) H5Pclose(dcpl);
    if (space >= 0) H5Sclose(space);
    return ok ? GB_OK : gb_error_set(GB_EDATA, "'%s' is corrupt: the chunk index of variable '%s' is not the "
                                     "one gearbench wrote", wk->path, name);
}

static herr_t walk_link(hid_t g, const char *name, const H5L_info_t *info, void *data);

/* every object of group g (the root, or the struct "meta"): its header read (HDF5
 * checks its checksum), a compact dataset's bytes read, a vector's chunk index walked */
static herr_t walk_link(hid_t g, const char *name, const H5L_info_t *info, void *data)
{
    m73_walk *wk = data;
    (void)info;
    wk->count++;
    hid_t o = H5Oopen(g, name, H5P_DEFAULT);
    H5O_info_t oi;
    if (o < 0 || H5Oget_info2(o, &oi, H5O_INFO_BASIC) < 0) {
        if (o >= 0) H5Oclose(o);
        wk->rc = gb_error_set(GB_EDATA, "'%s' is corrupt: variable '%s' cannot be read (checksum mismatch "
                              "or damaged header)", wk->path, name);
        return -1;
    }
    int rc = GB_OK;
    if (oi.type == H5O_TYPE_GROUP) {
        hsize_t idx = 0;
        if (H5Literate(o, H5_INDEX_NAME, H5_ITER_INC, &idx, walk_link, wk) < 0 && wk->rc == GB_OK)
            wk->rc = gb_error_set(GB_EDATA, "'%s' is corrupt: struct '%s' cannot be listed", wk->path, name);
        rc = wk->rc;
        if (rc == GB_OK)
            rc = check_fields(wk, o, name);
    } else if (oi.type == H5O_TYPE_DATASET) {
        hid_t dcpl = H5Dget_create_plist(o);
        H5D_layout_t layout = dcpl >= 0 ? H5Pget_layout(dcpl) : H5D_LAYOUT_ERROR;
        if (dcpl >= 0) H5Pclose(dcpl);
        if (layout == H5D_CHUNKED) {
            rc = walk_vector(wk, o, name);
        } else if (layout == H5D_COMPACT) {
            hid_t type = H5Dget_type(o), space = H5Dget_space(o);
            hssize_t np = space >= 0 ? H5Sget_simple_extent_npoints(space) : -1;
            size_t es = type >= 0 ? H5Tget_size(type) : 0;
            unsigned char *buf = np >= 0 && es > 0 && es <= 16 && np <= 65536 ? malloc((size_t)np * es + 1) : NULL;
            if (buf == NULL || H5Dread(o, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
                rc = gb_error_set(GB_EDATA, "'%s' is corrupt: variable '%s' cannot be read", wk->path, name);
            free(buf);
            if (type >= 0) H5Tclose(type);
            if (space >= 0) H5Sclose(space);
        } else {
            rc = gb_error_set(GB_EDATA, "'%s' is corrupt: variable '%s' is not laid out as gearbench writes it",
                              wk->path, name);
        }
    }
    H5Oclose(o);
    if (rc != GB_OK) {
        wk->rc = rc;
        return -1;
    }
    return 0;
}

int gb_io_mat73_ours(const unsigned char *head, size_t n)
{
    const size_t l = strlen(GB_IO_MAT73_PREFIX);
    return n >= l && memcmp(head, GB_IO_MAT73_PREFIX, l) == 0;
}

int gb_io_mat73_verify(const char *path, off_t size, size_t *variables)
{
    m73_walk wk = { .path = path, .size = size, .rc = GB_OK };
    gb_io_hdf5_lock();
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) {
        wk.rc = gb_error_set(GB_EDATA, "'%s' is corrupt: HDF5 cannot open it", path);
    } else {
        hsize_t idx = 0;
        if (H5Literate(f, H5_INDEX_NAME, H5_ITER_INC, &idx, walk_link, &wk) < 0 && wk.rc == GB_OK)
            wk.rc = gb_error_set(GB_EDATA, "'%s' is corrupt: its variables cannot be listed", path);
        H5Fclose(f);
    }
    H5Eclear2(H5E_DEFAULT);
    gb_io_hdf5_unlock();
    free(wk.addr);
    if (variables != NULL)
        *variables = wk.count;
    return wk.rc;
}
