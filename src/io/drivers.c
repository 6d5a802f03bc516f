/* The table of recording drivers and what every format shares (see driver.h):
 * detection by content (the drivers' probes in turn, never by extension), the checks
 * before any reader runs, reading a whole recording through any driver, and the write
 * dispatch by format or file name ending. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "driver.h"
#include "recording_internal.h"
#include "isolate.h"
#include "common/big_alloc.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

/* Probe order matters where one format hides inside another: a MAT v7.3 file is HDF5
 * behind a MATLAB header, and libsndfile reads some MAT v4/v5 files as audio; the text
 * formats come before libsndfile, which accepts almost anything as raw audio. */
const gb_io_driver *const gb_io_drivers[] = {
    &gb_io_driver_mat,
    &gb_io_driver_hdf5,
    &gb_io_driver_tdms,
    &gb_io_driver_uff58,
    &gb_io_driver_csv,
    &gb_io_driver_sndfile,
    NULL
};

const gb_io_driver *gb_io_driver_of(gb_format format)
{
    for (size_t k = 0; gb_io_drivers[k] != NULL; k++)
        if (gb_io_drivers[k]->format == format)
            return gb_io_drivers[k];
    return NULL;
}

/* Existence, type and size: the GB_ENOINPUT cases every reader shares. */
static int check_input(const char *path, off_t *size)
{
    struct stat st;
    if (path == NULL || path[0] == '\0')
        return gb_error_set(GB_ENOINPUT, "empty input path");
    if (stat(path, &st) != 0)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': it is a folder", path);
    if (!S_ISREG(st.st_mode))
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': not a regular file", path);
    FILE *fp = fopen(path, "rb");
    if (fp == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    fclose(fp);
    if (st.st_size == 0)
        return gb_error_set(GB_ENOINPUT, "cannot read '%s': the file is empty", path);
    *size = st.st_size;
    return GB_OK;
}

static int detect(const char *path, off_t size, const gb_io_driver **out)
{
    unsigned char head[GB_IO_PROBE_BYTES];
    FILE *fp = fopen(path, "rb");
    if (fp == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    size_t n = fread(head, 1, sizeof head, fp);
    int failed = ferror(fp);
    fclose(fp);
    if (failed || n == 0)
        return gb_error_set(GB_ENOINPUT, "cannot read '%s'", path);
    const gb_io_probe p = { .path = path, .size = size, .head = head, .n = n };
    for (size_t k = 0; gb_io_drivers[k] != NULL; k++)
        if (gb_io_drivers[k]->probe(&p)) {
            *out = gb_io_drivers[k];
            return GB_OK;
        }
    char tried[512];
    size_t used = 0;
    tried[0] = '\0';
    for (size_t k = 0; gb_io_drivers[k] != NULL && used < sizeof tried; k++) {
        int w = snprintf(tried + used, sizeof tried - used, "%s%s", k ? ", " : "",
                         gb_io_drivers[k]->what);
        if (w < 0)
            break;
        used += (size_t)w;
    }
    return gb_error_set(GB_ENOINPUT, "cannot read '%s': not a recording format gearbench reads "
                        "(tried: %s)", path, tried);
}

int gb_recording_detect(const char *path, gb_format *format)
{
    off_t size;
    int rc = check_input(path, &size);
    if (rc != GB_OK)
        return rc;
    if (format == NULL)
        return gb_error_set(GB_EINVAL, "no output for the format");
    const gb_io_driver *d = NULL;
    if (detect(path, size, &d) != GB_OK)
        return gb_error_code();
    *format = d->format;
    return GB_OK;
}

static int check_units(const gb_read_options *opt)
{
    for (size_t i = 0; opt != NULL && opt->units != NULL && i < opt->n_units; i++) {
        const char *u = opt->units[i], *eq = u ? strchr(u, '=') : NULL;
        if (eq == NULL || eq == u)
            return gb_error_set(GB_EINVAL, "unit '%s' is not CH=UNIT", u ? u : "");
    }
    if (opt != NULL && (opt->rate_hz < 0.0 || opt->rate_hz != opt->rate_hz || opt->rate_hz > 1e12))
        return gb_error_set(GB_EINVAL, "sample rate %g Hz is not in (0, 1e12]", opt->rate_hz);
    return GB_OK;
}

gb_io_reader *gb_io_open(const char *path, const gb_read_options *opt, const gb_io_driver **driver)
{
    off_t size;
    if (check_input(path, &size) != GB_OK || gb_io_selection_check(opt) != GB_OK ||
        check_units(opt) != GB_OK)
        return NULL;
    const gb_io_driver *d = NULL;
    if (opt != NULL && opt->format != GB_FORMAT_AUTO) {
        if ((d = gb_io_driver_of(opt->format)) == NULL) {
            gb_error_set(GB_EINVAL, "unknown input format %d", (int)opt->format);
            return NULL;
        }
    } else if (detect(path, size, &d) != GB_OK) {
        return NULL;
    }
    if (opt != NULL && opt->names != NULL && d->format != GB_FORMAT_SNDFILE) {
        gb_error_set(GB_EINVAL, "channel names can only be given for audio files; '%s' is %s",
                     path, d->what);
        return NULL;
    }
    if (d->isolate && gb_io_isolated_open(d, path, opt) != GB_OK)
        return NULL;
    gb_io_reader *r = d->open(path, size, opt);
    if (r == NULL)
        return NULL;
    for (size_t i = 0; i < r->n; i++) {
        const char *u = gb_io_unit_override(opt, r->ch[i].name);
        if (u != NULL)
            r->ch[i].unit = u;   /* owned by opt, which outlives the open call's users */
    }
    if (driver != NULL)
        *driver = d;
    return r;
}

void gb_io_close(gb_io_reader *r)
{
    if (r != NULL)
        r->ops->close(r);
}

int gb_io_read_range(gb_io_reader *r, size_t i, size_t o, double *out, size_t len)
{
    if (len == 0)
        return GB_OK;
    if (r->ch[i].data != NULL) {
        memcpy(out, r->ch[i].data + o, len * sizeof *out);
        return GB_OK;
    }
    return r->ops->read(r, i, o, out, len);
}

int gb_io_load(gb_io_reader *r, size_t i, double **data)
{
    const gb_channel *c = &r->ch[i];
    *data = NULL;
    if (c->length == 0)
        return GB_OK;
    if (c->data == NULL && r->ops->load != NULL)
        return r->ops->load(r, i, data);
    size_t bytes;
    if (gb_io_mul_size(c->length, sizeof(double), &bytes, "channel") != GB_OK)
        return GB_ENOMEM;
    double *x = gb_big_alloc(bytes);
    if (x == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory for channel '%s' (%zu samples)", c->name, c->length);
    int rc = gb_io_read_range(r, i, 0, x, c->length);
    if (rc != GB_OK) {
        free(x);
        return rc;
    }
    *data = x;
    return GB_OK;
}

const char *gb_io_unit_override(const gb_read_options *opt, const char *name)
{
    if (opt == NULL || opt->units == NULL || name == NULL)
        return NULL;
    const size_t len = strlen(name);
    const char *found = NULL;
    for (size_t i = 0; i < opt->n_units; i++) {
        const char *u = opt->units[i];
        if (u != NULL && strncmp(u, name, len) == 0 && u[len] == '=')
            found = u + len + 1;   /* the last one given wins */
    }
    return found;
}

int gb_io_rate_required(const gb_read_options *opt, const char *path, const char *name, double *rate)
{
    if (opt != NULL && opt->rate_hz > 0.0) {
        *rate = opt->rate_hz;
        return GB_OK;
    }
    return gb_error_set(GB_EDATA, "'%s': channel '%s' carries no sample rate: give it with "
                        "--rate HZ", path, name);
}

gb_recording *gb_recording_read(const char *path, const gb_read_options *opt)
{
    const gb_io_driver *d = NULL;
    gb_io_reader *r = gb_io_open(path, opt, &d);
    if (r == NULL)
        return NULL;
    gb_recording *rec = NULL;
    int rc = GB_OK;
    if (r->ops->take != NULL) {
        /* a driver that built the recording in memory hands it over whole */
        rec = r->ops->take(r);
        rc = rec != NULL ? GB_OK : gb_error_code();
        for (size_t i = 0; rc == GB_OK && i < gb_recording_count(rec); i++) {
            gb_channel c;
            gb_recording_channel(rec, i, &c);
            const char *u = gb_io_unit_override(opt, c.name);
            if (u != NULL)
                rc = gb_recording_set_unit(rec, i, u);
        }
    } else {
        rec = gb_recording_create();
        rc = rec != NULL ? GB_OK : GB_ENOMEM;
        /* each channel lands once, in its own buffer, handed to the recording */
        for (size_t i = 0; rc == GB_OK && i < r->n; i++) {
            const gb_channel *c = &r->ch[i];
            double *data = NULL;
            rc = gb_io_load(r, i, &data);
            if (rc == GB_OK) {
                rc = gb_recording_add_owned(rec, c->name, c->unit, c->sample_rate, data, c->length);
                if (rc == GB_OK)
                    rc = gb_recording_set_ppr(rec, gb_recording_count(rec) - 1, c->ppr);
                if (rc != GB_OK)
                    gb_error_prefix("'%s': ", path);
            }
        }
        if (rc == GB_OK && r->ops->meta != NULL)
            rc = r->ops->meta(r, rec);
    }
    gb_io_close(r);
    if (rc != GB_OK) {
        gb_recording_destroy(rec);
        return NULL;
    }
    gb_io_set_source_format(rec, d->format);
    return rec;
}

/* The writer a name ending selects (GB_FORMAT_AUTO); HDF5 for every other name. */
static const gb_io_driver *writer_for(const char *path)
{
    const size_t len = strlen(path);
    for (size_t k = 0; gb_io_drivers[k] != NULL; k++) {
        const char *const *ext = gb_io_drivers[k]->extensions;
        for (size_t e = 0; ext != NULL && ext[e] != NULL; e++) {
            const size_t el = strlen(ext[e]);
            if (len > el && strcasecmp(path + len - el, ext[e]) == 0)
                return gb_io_drivers[k];
        }
    }
    return &gb_io_driver_hdf5;
}

gb_format gb_recording_format_for_path(const char *path)
{
    return path != NULL ? writer_for(path)->format : GB_FORMAT_HDF5;
}

int gb_recording_write(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    if (rec == NULL)
        return gb_error_set(GB_EINVAL, "no recording to write");
    if (path == NULL || path[0] == '\0')
        return gb_error_set(GB_EINVAL, "empty output path");
    gb_write_options o = { .format = GB_FORMAT_AUTO, .deflate_level = 4 };
    if (opt != NULL)
        o = *opt;
    if (o.deflate_level == -1)
        o.deflate_level = 4;
    if (o.deflate_level < 0 || o.deflate_level > 9)
        return gb_error_set(GB_EINVAL, "deflate level %d is not in [0, 9] (or -1)", o.deflate_level);
    const gb_io_driver *d = o.format == GB_FORMAT_AUTO ? writer_for(path) : gb_io_driver_of(o.format);
    if (d == NULL)
        return gb_error_set(GB_EINVAL, "unknown output format %d", (int)o.format);
    if (d->write == NULL)
        return gb_error_set(GB_EINVAL, "cannot write '%s': %s files are read-only here; write "
                            "HDF5, CSV, MAT, TDMS or UFF58", path, d->what);
    return d->write(rec, path, &o);
}

/* ---- a recording read whole at open, served from memory ---- */

typedef struct memory_reader {
    gb_io_reader base;
    gb_recording *rec;
} memory_reader;

static void memory_close(gb_io_reader *r)
{
    memory_reader *m = (memory_reader *)r;
    gb_recording_destroy(m->rec);
    free(m->base.ch);
    free(m);
}

static gb_recording *memory_take(gb_io_reader *r)
{
    memory_reader *m = (memory_reader *)r;
    gb_recording *rec = m->rec;
    m->rec = NULL;
    m->base.n = 0;
    return rec;
}

static const gb_io_reader_ops memory_ops = { .close = memory_close, .take = memory_take };

gb_io_reader *gb_io_memory_reader(gb_recording *rec)
{
    if (rec == NULL)
        return NULL;
    memory_reader *m = calloc(1, sizeof *m);
    const size_t n = gb_recording_count(rec);
    gb_channel *ch = calloc(n ? n : 1, sizeof *ch);
    if (m == NULL || ch == NULL) {
        free(m);
        free(ch);
        gb_recording_destroy(rec);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < n; i++)
        gb_recording_channel(rec, i, &ch[i]);
    m->base = (gb_io_reader){ .ops = &memory_ops, .n = n, .ch = ch };
    m->rec = rec;
    return &m->base;
}

int gb_io_meta(gb_io_reader *r, gb_recording *rec)
{
    if (r->ops->meta != NULL)
        return r->ops->meta(r, rec);
    if (r->ops != &memory_ops)
        return GB_OK;
    const gb_recording *src = ((memory_reader *)r)->rec;
    return src != NULL ? gb_recording_meta_copy(rec, src) : GB_OK;
}
