/* src/io/recording_stream.h — a recording file opened for reading channel by channel:
 * the io layer's interface to the layers above it (src/chain; docs/design.md "The io
 * stream interface"), not public and not installed; src/dsp never includes it. The
 * contract: one forward reader per channel, sources and windows owned by the stream and
 * valid until close, one thread at a time per stream. The measurement chain reads its tach (whole up to 8 Mi samples, else a
 * window at a time for its edges) and every other channel
 * forward through a sample source, so that an HDF5 recording's channels are never built
 * whole in memory: a piece (one chunk) at a time is inflated into a small window the
 * resampler reads from. Formats whose driver reads the whole file at open (compressed
 * audio) are served from memory.
 * What it reads is what gb_recording_read would give, to the bit; its errors are
 * gb_recording_read's. One thread at a time per stream, except the reads of different
 * channels' sources where gb_recording_stream_concurrent says so. */
#ifndef GB_IO_RECORDING_STREAM_H
#define GB_IO_RECORDING_STREAM_H

#include "gearbench/recording.h"
#include "../common/sample_source.h"

#include <stddef.h>

typedef struct gb_recording_stream gb_recording_stream;

/* Open `path` with gb_recording_read's options (format, audio names, a channel
 * selection). HDF5: the layout, every selected channel's shape and attributes are
 * checked now, the data read later. NULL on error (gb_recording_read's codes). */
gb_recording_stream *gb_recording_stream_open(const char *path, const gb_read_options *opt);
/* A stream over a recording in memory (not copied, not owned: it must outlive the
 * stream), so that one piece of code can walk both; GB_ENOMEM only. */
gb_recording_stream *gb_recording_stream_wrap(const gb_recording *rec);
void gb_recording_stream_close(gb_recording_stream *s);   /* NULL: no-op */

gb_format gb_recording_stream_format(const gb_recording_stream *s);
size_t gb_recording_stream_count(const gb_recording_stream *s);
/* Channel i's name, unit, rate, ppr and length; data is the whole channel when it is
 * in memory (formats other than HDF5, or after gb_recording_stream_load), else NULL.
 * Pointers owned by the stream. GB_EINVAL when out of range. */
int gb_recording_stream_channel(const gb_recording_stream *s, size_t i, gb_channel *out);
/* Index of channel `name`, or -1. */
int gb_recording_stream_find(const gb_recording_stream *s, const char *name);
/* Channel `name`, or GB_ENOTFOUND listing what there is (and naming the file, for an
 * opened one: the message of a read selection naming an absent channel). */
int gb_recording_stream_get(const gb_recording_stream *s, const char *name, gb_channel *out);

/* The whole channel i in memory (read once, kept by the stream until close); NULL on
 * a read error (GB_EDATA, GB_ENOMEM) or for an empty channel (no error). */
const double *gb_recording_stream_load(gb_recording_stream *s, size_t i);
/* A source over channel i for one forward reader: in memory, its data; else a window
 * of about one chunk + the span asked for, refilled piece by piece (owned by the
 * stream, valid until close; one source per channel). GB_EINVAL out of range,
 * GB_ENOMEM. */
int gb_recording_stream_source(gb_recording_stream *s, size_t i, gb_sample_source *src);

/* 1 when sources over different channels may be read from different threads at once
 * (one thread per channel): a recording in memory, or a gearbench HDF5 file (its driver
 * takes the HDF5 lock itself and undoes each channel's chunks in that channel's own
 * buffers, outside the lock); 0 for the other formats, whose readers share state
 * between channels (a cache of interleaved frames): read them one at a time. */
int gb_recording_stream_concurrent(const gb_recording_stream *s);

/* The stream behind a public gb_recording_file (recording.h), for the library's
 * streamed readers (gb_tach_from_file_pulses). */
struct gb_recording_file;
gb_recording_stream *gb_recording_file_stream(struct gb_recording_file *f);

#endif
