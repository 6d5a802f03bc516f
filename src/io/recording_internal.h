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
/* gb_recording_writer_create once drivers.c has checked path and options: opt is
 * complete (deflate level 0..9) and the format is HDF5. */
gb_recording_writer *gb_io_hdf5_writer_create(const char *path, const gb_write_options *opt);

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
