/* What every format shares on the way in and out (see driver.h): detection by content
 * (the drivers' probes in turn, never by extension), the checks before any reader
 * runs, reading a whole recording through any driver, and the write dispatch by
 * format or file name ending. The table of drivers is in driver_table.c, the
 * operations on an open reader the drivers call back in reader.c. */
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

/* opt (may be NULL) completed: GB_FORMAT_AUTO and deflate level 4 by default, -1 for
 * the default level; GB_EINVAL for a level outside [0, 9]. */
int gb_io_write_options(const gb_write_options *opt, gb_write_options *o)
{
    *o = (gb_write_options){ .format = GB_FORMAT_AUTO, .deflate_level = 4 };
    if (opt != NULL)
        *o = *opt;
    if (o->deflate_level == -1)
        o->deflate_level = 4;
    if (o->deflate_level < 0 || o->deflate_level > 9)
        return gb_error_set(GB_EINVAL, "deflate level %d is not in [0, 9] (or -1)", o->deflate_level);
    return GB_OK;
}

int gb_recording_write(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    if (rec == NULL)
        return gb_error_set(GB_EINVAL, "no recording to write");
    if (path == NULL || path[0] == '\0')
        return gb_error_set(GB_EINVAL, "empty output path");
    gb_write_options o;
    if (gb_io_write_options(opt, &o) != GB_OK)
        return GB_EINVAL;
    const gb_io_driver *d = o.format == GB_FORMAT_AUTO ? gb_io_writer_for(path) : gb_io_driver_of(o.format);
    if (d == NULL)
        return gb_error_set(GB_EINVAL, "unknown output format %d", (int)o.format);
    if (d->write == NULL)
        return gb_error_set(GB_EINVAL, "cannot write '%s': %s files are read-only here; write "
                            "HDF5, CSV, MAT, TDMS or UFF58", path, d->what);
    return d->write(rec, path, &o);
}


