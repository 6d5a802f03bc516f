/* The operations on an open reader (see driver.h) and the helpers the drivers share:
 * closing, reading a range or a whole channel whatever the driver holds, the unit
 * overrides and the rate a file must carry, and the reader over a recording read
 * whole at open. Calls no driver and not the table (driver_table.c), so that every
 * driver may call it. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "driver.h"
#include "recording_internal.h"
#include "common/big_alloc.h"

#include <stdlib.h>
#include <string.h>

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
