/* Internal plumbing shared by the recording readers and writers (src/io/recording*.c):
 * the per-format entry points, channel selection (gb_read_options.channels), the
 * HDF5 lock and a few helpers. Not installed; not an interface. */
#ifndef GB_RECORDING_INTERNAL_H
#define GB_RECORDING_INTERNAL_H

#include "gearbench/recording.h"

#include <stddef.h>
#include <sys/types.h>

/* Per-format readers: `path` exists and is a regular file of `file_size` > 0 bytes.
 * They return NULL after gb_error_set. */
gb_recording *gb_io_read_hdf5(const char *path, off_t file_size, const gb_read_options *opt);
gb_recording *gb_io_read_sndfile(const char *path, off_t file_size, const gb_read_options *opt);
gb_recording *gb_io_read_csv(const char *path, off_t file_size, const gb_read_options *opt);

/* An HDF5 recording open for reading channel by channel (src/io/recording_hdf5.c): the
 * root, /channels and every selected channel's shape and attributes checked at open
 * (the same errors as gb_io_read_hdf5), its data read later, piece by piece. Each call
 * takes the HDF5 lock itself; one thread at a time per stream. */
typedef struct gb_h5_stream gb_h5_stream;
gb_h5_stream *gb_io_hdf5_stream_open(const char *path, off_t file_size, const gb_read_options *opt);
void gb_io_hdf5_stream_close(gb_h5_stream *s);
/* The selected channels, in storage order; info i has data NULL. */
size_t gb_io_hdf5_stream_count(const gb_h5_stream *s);
const gb_channel *gb_io_hdf5_stream_info(const gb_h5_stream *s, size_t i);
/* out[len] = samples [o, o + len) of channel i (o + len <= its length), any range:
 * the chunk last undone is kept per channel, so reading forward in small steps
 * inflates each chunk once. GB_EDATA (naming the file and channel) on a read error. */
int gb_io_hdf5_stream_read(gb_h5_stream *s, size_t i, size_t o, double *out, size_t len);
/* The whole channel i into a new buffer (gb_big_alloc; the caller frees it; NULL for
 * an empty channel). */
int gb_io_hdf5_stream_load(gb_h5_stream *s, size_t i, double **data);

/* gb_recording_read's checks before any reader runs: `path` is a readable, non-empty
 * regular file (GB_ENOINPUT), `opt` a valid selection, the format (opt's or detected)
 * into *format, `names` only for audio (GB_EINVAL). */
int gb_io_read_prepare(const char *path, const gb_read_options *opt, off_t *size, gb_format *format);

int gb_io_write_hdf5(const gb_recording *rec, const char *path, int float32, int deflate_level);
int gb_io_write_csv(const gb_recording *rec, const char *path);

/* True when the file's first bytes are a CSV recording header (after '#' comment
 * lines): the first field of the first other line is `time_s`. */
int gb_io_looks_like_csv(const char *path);
/* True when the HDF5 signature sits at offset 0, 512, 1024, 2048, ... */
int gb_io_looks_like_hdf5(const char *path, off_t file_size);

/* HDF5 1.10 is not safe to call from several threads on every build: every HDF5 call
 * in the library happens between these two (a static, non-recursive mutex). */
void gb_io_hdf5_lock(void);
void gb_io_hdf5_unlock(void);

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
