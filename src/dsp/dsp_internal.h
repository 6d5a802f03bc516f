/* Helpers shared by the angle-domain files of src/dsp (not a public interface). */
#ifndef GB_DSP_INTERNAL_H
#define GB_DSP_INTERNAL_H

#include <stddef.h>

/* Index of the first NaN/Inf in x[n], or n when all are finite; vectorised. */
size_t gb_first_nonfinite(const double *x, size_t n);

/* malloc for big buffers: released by free(), NULL when out of memory. From 2 MiB up
 * the block is 2 MiB aligned and advised as transparent huge pages, which makes
 * first touching it several times cheaper. Thread-safe. */
void *gb_big_alloc(size_t bytes);

#endif
