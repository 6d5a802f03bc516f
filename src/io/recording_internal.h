/* Internal plumbing shared by the recording readers and writers (src/io/recording*.c):
 * the per-format entry points, channel selection (gb_read_options.channels), the
 * HDF5 lock and a few helpers. Not installed; not an interface. */
#ifndef GB_RECORDING_INTERNAL_H
#define GB_RECORDING_INTERNAL_H

#include "gearbench/recording.h"

#include <stddef.h>
#include <sys/types.h>

/* The in-memory readers behind the CSV and audio drivers: `path` exists and is a
 * regular file of `file_size` > 0 bytes. NULL after gb_error_set. */
gb_recording *gb_io_read_sndfile(const char *path, off_t file_size, const gb_read_options *opt);

/* HDF5 1.10 is not safe to call from several threads on every build: every HDF5 call
 * in the library happens between these two (a static, non-recursive mutex). */
void gb_io_hdf5_lock(void);
void gb_io_hdf5_unlock(void);
/* opt (may be NULL) completed: GB_FORMAT_AUTO and deflate level 4 by default, -1 for
 * the default level; GB_EINVAL for a level outside [0, 9] (src/io/drivers.c). */
int gb_io_write_options(const gb_write_options *opt, gb_write_options *o);

/* The appending writer of HDF5 (gb_recording_writer_* behind src/io/recording_writer.c;
 * the same contracts): create once the path and options are checked (opt complete,
 * deflate level 0..9). */
typedef struct gb_io_hdf5_writer gb_io_hdf5_writer;
gb_io_hdf5_writer *gb_io_hdf5_writer_create(const char *path, const gb_write_options *opt);
int gb_io_hdf5_writer_add(gb_io_hdf5_writer *w, const char *name, const char *unit,
                          double sample_rate, int ppr, size_t length);
int gb_io_hdf5_writer_append(gb_io_hdf5_writer *w, size_t i, const double *x, size_t n);
int gb_io_hdf5_writer_finish(gb_io_hdf5_writer *w, const gb_recording *meta);
void gb_io_hdf5_writer_abort(gb_io_hdf5_writer *w);

/* The appending writers of the row formats (CSV, WAV/W64/RF64): every channel at one
 * rate and length, written a row at a time. gb_recording_writer gathers each channel's
 * samples until every channel has some, then hands the rows over. */
typedef struct gb_io_row_format {
    /* The channels (name, unit, rate, ppr, length; no data) are final: check them
     * (GB_EINVAL) and open the output (GB_ECANTCREAT). *ctx for the calls below. */
    int (*begin)(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                 size_t n);
    /* Rows [first, first + m) of every channel: x[i][k] is channel i's sample first + k. */
    int (*rows)(void *ctx, size_t first, size_t m, const double *const *x);
    /* Every row is written: the metadata (meta may be NULL), then the commit. ctx is
     * freed either way. */
    int (*finish)(void *ctx, const gb_recording *meta);
    void (*abort)(void *ctx);   /* ctx freed, nothing left behind */
} gb_io_row_format;
extern const gb_io_row_format gb_io_csv_rows;     /* recording_csv.c */
extern const gb_io_row_format gb_io_audio_rows;   /* recording_sndfile.c: WAV, W64, RF64 */

/* Channel selection. A NULL selection (or n_channels == 0 with channels NULL) selects
 * everything. gb_io_selection_check validates the request itself (no duplicates, no
 * empty names; GB_EINVAL). */
int gb_io_selection_check(const gb_read_options *opt);
int gb_io_selected(const gb_read_options *opt, const char *name);
/* GB_ENOTFOUND naming the first requested channel absent from names[n], and listing
 * the available ones; GB_OK when every requested channel is present. */
int gb_io_selection_missing(const gb_read_options *opt, const char *path,
                            const char *const *names, size_t n);

/* Where the data came from (set by gb_recording_read). */
void gb_io_set_source_format(gb_recording *rec, gb_format format);

/* Checked n * size for allocations: GB_OK and *out, or GB_ENOMEM with a message. */
int gb_io_mul_size(size_t n, size_t size, size_t *out, const char *what);

#endif
