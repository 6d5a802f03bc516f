/* A tach from a pulse channel of an opened recording file, read a window at a time
 * (docs/tach.md): the recording-facing part of the tachometer, above src/dsp (which works
 * on arrays only) and src/io (which gives the samples), docs/design.md. */
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "common/big_alloc.h"
#include "dsp/tach_internal.h"
#include "io/recording_stream.h"

#include <stdlib.h>

gb_tach *gb_tach_from_file_pulses(struct gb_recording_file *f, size_t channel, size_t first,
                                  size_t count, const gb_tach_options *opt)
{
    if (gb_tach_options_check(opt) != GB_OK)
        return NULL;
    gb_recording_stream *s = f != NULL ? gb_recording_file_stream(f) : NULL;
    gb_channel ch;
    gb_sample_source src;
    if (s == NULL || gb_recording_stream_channel(s, channel, &ch) != GB_OK ||
        first > ch.length || count > ch.length - first) {
        gb_error_set(GB_EINVAL, "gb_tach_from_file_pulses: no channel %zu or samples %zu + %zu past it",
                     channel, first, count);
        return NULL;
    }
    if (gb_recording_stream_source(s, channel, &src) != GB_OK)
        return NULL;
    double *times = NULL;
    size_t n = 0;
    int whole = 0;
    if (ch.length == 0 || count == 0 || (ch.data == NULL && count <= gb_tach_stream_min())) {
        whole = 1;   /* the whole detector's own message; a short channel in one pass */
    } else if (gb_edges_detect_source(&src, first, count, ch.sample_rate, &opt->edges, &times, &n,
                                      &whole) != GB_OK) {
        return NULL;
    }
    if (whole) {
        /* the samples of the range, in one pass (the channel itself when in memory) */
        if (ch.data != NULL || count == 0)
            return gb_tach_from_pulses(ch.data != NULL ? ch.data + first : NULL, count, ch.sample_rate, opt);
        double *x = gb_big_alloc(count * sizeof *x);
        if (x == NULL) {
            gb_error_set(GB_ENOMEM, "out of memory for %zu samples", count);
            return NULL;
        }
        gb_tach *t = NULL;
        if (gb_recording_file_read(f, channel, first, x, count) == GB_OK)
            t = gb_tach_from_pulses(x, count, ch.sample_rate, opt);
        free(x);
        return t;
    }
    return gb_tach_from_edges_owned(times, n, opt);
}

