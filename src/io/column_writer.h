/* src/io/column_writer.h — formats that take a recording a channel's block at a time
 * (gb_recording_writer, recording_writer.c; not public). Unlike gb_io_row_format, the
 * channels need not share a rate or a length, and each is appended on its own: the
 * format keeps what it needs (a block per channel, or the channel in a scratch file
 * beside the output) and lays out the file at finish. */
#ifndef GB_IO_COLUMN_WRITER_H
#define GB_IO_COLUMN_WRITER_H

#include "gearbench/recording.h"
#include <stddef.h>

typedef struct gb_io_column_format {
    /* The channels (name, unit, rate, ppr, length; no data) are final: check them
     * (GB_EINVAL) and make ready (GB_ECANTCREAT). *ctx for the calls below; ch stays
     * valid until finish or abort. */
    int (*begin)(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                 size_t n);
    /* The next n samples of channel i (i < n channels, never past its length: the
     * caller checks). */
    int (*append)(void *ctx, size_t i, const double *x, size_t n);
    /* Every sample is in: the metadata (meta may be NULL), then the commit. ctx is freed
     * either way. */
    int (*finish)(void *ctx, const gb_recording *meta);
    void (*abort)(void *ctx);   /* ctx freed, nothing left behind */
} gb_io_column_format;

extern const gb_io_column_format gb_io_tdms_columns;    /* recording_tdms.c */
extern const gb_io_column_format gb_io_uff58_columns;   /* recording_uff58.c */
extern const gb_io_column_format gb_io_mat5_columns;    /* mat_writer.c: MAT v5 */
extern const gb_io_column_format gb_io_mat73_columns;   /* mat73_writer.c: MAT v7.3 */
extern const gb_io_column_format gb_io_mat4_columns;    /* mat4_writer.c: MAT v4 */

/* MAT's rules for the names the layout of `version` (4, 5 or 73) uses (recording_mat.c,
 * check_write_names): channels without samples, meta's keys when meta is not NULL (v4:
 * top-level variables, so no key may be another variable's name). *one_rate: 1 when every
 * channel has the first one's rate (one variable "fs"). The MAT column formats do not
 * call it (recording_mat.c calls them, not the other way): their callers do, before
 * begin and before finish. */
int gb_io_mat_check_names(const gb_channel *ch, size_t n, const gb_recording *meta, const char *path,
                          int version, int *one_rate);

/* What every MAT layout needs of the channels, for the MAT writers' begin (mat_writer.c):
 * at least one, each a vector of at least 2 samples (GB_EINVAL naming the channel and
 * path); *one_rate: 1 when every channel has the first one's rate. */
int gb_io_mat_check_vectors(const gb_channel *ch, size_t n, const char *path, int *one_rate);

/* A whole recording through a column format: every channel appended at once. */
int gb_io_columns_write(const gb_io_column_format *f, const gb_recording *rec, const char *path,
                        const gb_write_options *opt);

#endif
