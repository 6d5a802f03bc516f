/* gearbench/recording.h — a recording is a set of named 1-D channels, each with its
 * own sample rate (docs/io.md). Read from the HDF5 `gearbench-recording` layout,
 * from anything libsndfile reads (WAV, RF64, W64, FLAC, ...; channel names from a
 * NAME.channels sidecar or a --names list), or from CSV; written as HDF5 or CSV.
 * The format of an input is detected from its content, not its extension.
 *
 * Ownership: a gb_recording owns its channels; every pointer handed out by an
 * accessor stays valid until the recording is destroyed or the channel removed.
 * Thread safety: a recording may be read from several threads at once; modifying
 * calls need exclusive access. gb_recording_read/write may be called from several
 * threads at once (on different recordings/paths): every HDF5 call inside the
 * library is serialised by one internal mutex, because HDF5 1.10 is not thread-safe
 * on every build. Code outside the library that calls HDF5 itself while other
 * threads read or write recordings must not do so concurrently. */
#ifndef GEARBENCH_RECORDING_H
#define GEARBENCH_RECORDING_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_recording gb_recording;

/* A read-only view of one channel; all pointers are owned by the recording. */
typedef struct gb_channel {
    const char *name;      /* unique within the recording, non-empty */
    const char *unit;      /* "" when unknown */
    double sample_rate;    /* Hz, > 0 */
    int ppr;               /* pulses per revolution for pulse channels, 0 if none */
    size_t length;         /* number of samples */
    const double *data;    /* [length] values in engineering units (NaN/Inf allowed:
                              a recording stores what was measured); may be NULL
                              when length is 0 */
} gb_channel;

typedef enum gb_format {
    GB_FORMAT_AUTO = 0,    /* reading: detect from content; writing: from the file name's
                              ending (.csv, .mat, .tdms, .uff/.unv), else HDF5 */
    GB_FORMAT_HDF5,
    GB_FORMAT_SNDFILE,     /* read only */
    GB_FORMAT_CSV,
    GB_FORMAT_MAT,         /* MATLAB MAT v4, v5, v7.3 (libmatio) */
    GB_FORMAT_TDMS,        /* NI TDMS (our reader and writer, after NI's file format) */
    GB_FORMAT_UFF58        /* universal file dataset 58, ASCII and binary 58b */
} gb_format;

/* An empty recording; NULL when out of memory. */
GB_API gb_recording *gb_recording_create(void);
/* Frees everything; NULL is a no-op. */
GB_API void gb_recording_destroy(gb_recording *rec);

/* Add a channel, copying `data[n]`. Fails with GB_EINVAL on an empty or duplicate
 * name, a rate <= 0 or not finite; `unit` may be NULL. */
GB_API int gb_recording_add(gb_recording *rec, const char *name, const char *unit,
                     double sample_rate_hz, const double *data, size_t n);
/* Same, but takes ownership of malloc'd `data` (freed by the recording, also when
 * the call fails). */
GB_API int gb_recording_add_owned(gb_recording *rec, const char *name, const char *unit,
                           double sample_rate_hz, double *data, size_t n);
/* Remove a channel by index (later indices shift down). */
GB_API int gb_recording_remove(gb_recording *rec, size_t index);

GB_API size_t gb_recording_count(const gb_recording *rec);
/* Index of the channel called `name`, or -1 (no error recorded). */
GB_API int gb_recording_find(const gb_recording *rec, const char *name);
/* Fill `out` with a view of channel `index`; GB_EINVAL when out of range. */
GB_API int gb_recording_channel(const gb_recording *rec, size_t index, gb_channel *out);
/* View by name; GB_ENOTFOUND (with a message naming the channel and listing the
 * available ones) when absent. */
GB_API int gb_recording_get(const gb_recording *rec, const char *name, gb_channel *out);
/* Pulses per revolution of a pulse channel (>= 0). */
GB_API int gb_recording_set_ppr(gb_recording *rec, size_t index, int ppr);
GB_API int gb_recording_set_unit(gb_recording *rec, size_t index, const char *unit);

/* Metadata (HDF5 group /meta): numbers and strings keyed by name. Setting an
 * existing key replaces it. get_* return GB_ENOTFOUND when the key is absent. */
GB_API int gb_recording_set_meta_number(gb_recording *rec, const char *key, double value);
GB_API int gb_recording_set_meta_string(gb_recording *rec, const char *key, const char *value);
GB_API int gb_recording_get_meta_number(const gb_recording *rec, const char *key, double *value);
/* `*value` is owned by the recording. */
GB_API int gb_recording_get_meta_string(const gb_recording *rec, const char *key, const char **value);
GB_API size_t gb_recording_meta_count(const gb_recording *rec);
/* Key of meta entry `index`; `*is_number` tells which getter applies. NULL if out of range. */
GB_API const char *gb_recording_meta_key(const gb_recording *rec, size_t index, int *is_number);
/* Every meta entry of src set in dst (an existing key replaced), in src's order. */
GB_API int gb_recording_meta_copy(gb_recording *dst, const gb_recording *src);

typedef struct gb_read_options {
    gb_format format;             /* GB_FORMAT_AUTO to detect from content */
    const char *names;            /* audio files: "a,b,c" names the channels (overrides
                                     the sidecar); NULL: sidecar, else ch0, ch1, ... */
    const char *const *channels;  /* load only these channels (NULL: all); a name that
                                     is absent fails with GB_ENOTFOUND */
    size_t n_channels;
    double rate_hz;               /* > 0: the sample rate of channels whose file carries
                                     none (a bare MAT vector); 0: such a file fails with
                                     GB_EDATA naming the channel */
    const char *const *units;     /* "CH=UNIT" items: the unit of channel CH (replaces
                                     the file's); a CH the file lacks is ignored */
    size_t n_units;
} gb_read_options;

/* Read a recording. `opt` may be NULL (all channels, auto format). Each channel is
 * read straight into its own double buffer (block-wise for interleaved audio), so
 * the file's content is never held in memory twice. Returns NULL and records
 * GB_ENOINPUT (missing, unreadable, empty or foreign file), GB_EDATA (malformed
 * layout, truncated data, bad sidecar), GB_ENOTFOUND or GB_ENOMEM; GB_EINVAL for a
 * bad `opt` (`names` with the wrong count, empty or repeated items, or given for a
 * file that is not audio; a repeated name in `channels`).
 * HDF5: the gearbench-recording v1 layout; datasets float32/float64 (integer types
 * are converted too), 1-D; `sample_rate` finite > 0 required; fixed- or
 * variable-length strings; channels in creation order when tracked, else by name;
 * /meta attributes that are not single numbers or strings are left out. A dataset
 * that claims more samples than the file can hold is refused (GB_EDATA).
 * Audio: values as libsndfile returns doubles (integer PCM normalised to [-1, 1)),
 * times the sidecar's scale. Sidecar `PATH.channels`, else `PATH` with its extension
 * replaced by `.channels`; one line per channel of the file, in order:
 * `name [unit [scale [ppr]]]` (unit `-` for none, scale finite and non-zero,
 * default 1), `#` starts a comment. With `names`, the sidecar is not read (units
 * "", scale 1). CSV: see gb_recording_write; the first row's time is taken as 0,
 * the rate is `# sample_rate_hz` or (rows - 1) / (last - first time), and every
 * time must sit within 5 % of a sample interval of its uniform grid point.
 * TDMS: each numeric channel (named as in the file, or GROUP:CHANNEL when two groups
 * share a name), rate 1 / wf_increment, unit_string, ppr; file and group properties
 * as metadata; string/timestamp channels left out, extended floats refused (GB_EDATA);
 * docs/io.md lists the rules. */
GB_API gb_recording *gb_recording_read(const char *path, const gb_read_options *opt);

/* A recording file opened for reading in ranges, channel by channel, without holding
 * it whole: HDF5, MAT, TDMS, UFF58 and uncompressed audio are read where asked (a
 * chunk or a cache of frames at a time); CSV and compressed audio (FLAC, Ogg) are read
 * whole at open. The same values and errors as gb_recording_read with the same
 * options, to the bit. One thread at a time per handle. */
typedef struct gb_recording_file gb_recording_file;
/* NULL on error (gb_recording_read's codes; the data are read later, so a truncated
 * or corrupt sample block fails in gb_recording_file_read). */
GB_API gb_recording_file *gb_recording_file_open(const char *path, const gb_read_options *opt);
GB_API void gb_recording_file_close(gb_recording_file *f);            /* NULL: no-op */
GB_API gb_format gb_recording_file_format(const gb_recording_file *f);
GB_API size_t gb_recording_file_count(const gb_recording_file *f);
/* Channel i's name, unit, rate, ppr and length (pointers owned by f); data is the
 * whole channel when the format is held in memory, else NULL. GB_EINVAL out of range. */
GB_API int gb_recording_file_channel(const gb_recording_file *f, size_t i, gb_channel *out);
/* out[len] = samples [first, first + len) of channel i (first + len <= its length);
 * cheapest moving forward. GB_EINVAL out of range, GB_EDATA / GB_EIO / GB_ENOMEM. */
GB_API int gb_recording_file_read(gb_recording_file *f, size_t i, size_t first, double *out, size_t len);
/* Add the file's metadata (numbers and strings) to rec. */
GB_API int gb_recording_file_meta(gb_recording_file *f, gb_recording *rec);

/* Detect the format of a file from its content: the HDF5 signature at offset 0,
 * 512, 1024, ...; a text header whose first field is `time_s` (after '#' lines);
 * else whatever libsndfile opens. GB_FORMAT_HDF5 / _SNDFILE / _CSV into *format, or
 * GB_ENOINPUT when the file is missing, empty or none of them. */
GB_API int gb_recording_detect(const char *path, gb_format *format);

/* The format gb_recording_write chooses for `path` with GB_FORMAT_AUTO: .csv -> CSV,
 * .mat -> MAT, .tdms -> TDMS, .uff/.unv -> UFF58 (case-insensitive), else HDF5. */
GB_API gb_format gb_recording_format_for_path(const char *path);

/* The format a recording was read from; GB_FORMAT_AUTO for one built in memory. */
GB_API gb_format gb_recording_format(const gb_recording *rec);
/* "hdf5", "sndfile", "csv" or "auto" (never NULL). */
GB_API const char *gb_format_name(gb_format format);

typedef struct gb_write_options {
    gb_format format;   /* GB_FORMAT_AUTO: .csv -> CSV, anything else -> HDF5 */
    int float32;        /* HDF5: store float32 instead of float64 (halves the size) */
    int deflate_level;  /* HDF5: 1..9, -1 for the default (4); 0 = no compression
                           (then no shuffle either); a zeroed struct gives 0 */
    int mat_version;    /* MAT: 4, 5 or 73 (v7.3, HDF5-based); 0: 5 */
    int uff_binary;     /* UFF58: 1 for binary 58b, 0 for ASCII */
} gb_write_options;

/* Write all channels and metadata. `opt` may be NULL (format from the extension,
 * float64, deflate 4). HDF5: the gearbench-recording v1 layout, chunked (64 Ki
 * samples), shuffled and deflate-compressed, ppr/unit attributes (variable-length
 * UTF-8 strings), /meta; channel order is kept; names must not contain '/'.
 * float32 rounds each value to the nearest float (relative error <= 6e-8; NaN and
 * Inf kept). CSV: `# sample_rate_hz = R`, `# unit NAME = U`, `# ppr NAME = P` and
 * `# meta KEY = 1.5` / `# meta KEY = "text"` comment lines, then `time_s` plus one
 * column per channel (%.17g: exact round trip); needs every channel at one rate and
 * length and names without , " = or line breaks (GB_EINVAL otherwise).
 * The file is written to a temporary name beside `path` and renamed into place, so
 * a failure leaves no partial file and never clobbers an existing one. An HDF5 file
 * is built in memory first (its compressed size on top of the data), because HDF5
 * 1.10 cannot recover from a write that fails inside H5Fclose.
 * GB_ECANTCREAT / GB_EIO on failure. */
GB_API int gb_recording_write(const gb_recording *rec, const char *path, const gb_write_options *opt);

/* A recording written as its samples come, never held whole: HDF5, CSV and WAV / W64 /
 * RF64, with the bytes gb_recording_write would write (HDF5: its layout, chunks and
 * filters; CSV and audio: the same file and sidecar, checksums included). Add every
 * channel with its final length, then append each channel's samples in order, in blocks
 * of any size, channels in any interleaving; finish writes the metadata and renames the
 * file into place (a temporary name until then; abort or a failure removes it). HDF5
 * holds one 64 Ki-sample chunk per channel; CSV and audio, whose rows interleave every
 * channel, hold what each channel is ahead of the slowest one, and check the channels
 * (one rate and length, names the format takes: GB_EINVAL) at the first append.
 * create: NULL after GB_EINVAL (MAT, TDMS, UFF58, a bad deflate level) or
 * GB_ECANTCREAT; FLAC (its scale is each channel's peak) is refused with GB_EINVAL at
 * the first append. */
typedef struct gb_recording_writer gb_recording_writer;
GB_API gb_recording_writer *gb_recording_writer_create(const char *path, const gb_write_options *opt);
/* Before the first append; GB_EINVAL (a name with '/', a rate not finite > 0), GB_EIO. */
GB_API int gb_recording_writer_add(gb_recording_writer *w, const char *name, const char *unit,
                            double sample_rate, int ppr, size_t length);
/* The next n samples of channel i (in add order); GB_EINVAL past its length, GB_EIO. */
GB_API int gb_recording_writer_append(gb_recording_writer *w, size_t i, const double *x, size_t n);
/* meta (may be NULL): its metadata is written. GB_EINVAL when a channel has not all
 * its samples; GB_EIO, GB_ECANTCREAT. w is freed either way. */
GB_API int gb_recording_writer_finish(gb_recording_writer *w, const gb_recording *meta);
GB_API void gb_recording_writer_abort(gb_recording_writer *w);   /* NULL: no-op */

#ifdef __cplusplus
}
#endif
#endif
