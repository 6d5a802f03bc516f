/* src/common/sample_source.h — a channel's samples as a consumer that walks forward
 * through them sees them (not public): the resampler reads its blocks through one, and
 * a channel comes either whole from memory or piece by piece from a file
 * (src/io/recording_stream.c), without ever being built whole in memory. */
#ifndef GB_COMMON_SAMPLE_SOURCE_H
#define GB_COMMON_SAMPLE_SOURCE_H

#include <stddef.h>

typedef struct gb_sample_source {
    size_t length;        /* samples in the channel */
    const double *data;   /* [length]: the whole channel in memory, or NULL: use window */
    /* x[a, b) of the channel (a < b <= length) as p[0, b - a); valid until the next
     * call on this source. Cheapest when successive calls move forward; any range is
     * allowed. NULL after gb_error_set (a read error of the file behind it). */
    const double *(*window)(void *ctx, size_t a, size_t b);
    void *ctx;
} gb_sample_source;

/* x[a, b) of src (a < b <= src->length): a pointer into data, or the window's. */
static inline const double *gb_sample_window(const gb_sample_source *src, size_t a, size_t b)
{
    return src->data != NULL ? src->data + a : src->window(src->ctx, a, b);
}

#endif
