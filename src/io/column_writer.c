/* src/io/column_writer.c — a whole recording through a column format (column_writer.h). */
#include "column_writer.h"
#include "gearbench/error.h"

#include <stdlib.h>

int gb_io_columns_write(const gb_io_column_format *f, const gb_recording *rec, const char *path,
                        const gb_write_options *opt)
{
    const size_t n = gb_recording_count(rec);
    gb_channel *ch = calloc(n ? n : 1, sizeof *ch);
    if (ch == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        gb_recording_channel(rec, i, &ch[i]);
    void *ctx = NULL;
    int rc = f->begin(&ctx, path, opt, ch, n);
    for (size_t i = 0; rc == GB_OK && i < n; i++)
        if (ch[i].length > 0)
            rc = f->append(ctx, i, ch[i].data, ch[i].length);
    if (rc == GB_OK)
        rc = f->finish(ctx, rec);
    else if (ctx != NULL)
        f->abort(ctx);
    free(ch);
    return rc;
}
