/* Helpers shared by the angle-domain files of src/dsp (not a public interface). */
#ifndef GB_DSP_INTERNAL_H
#define GB_DSP_INTERNAL_H

#include <stddef.h>

/* Index of the first NaN/Inf in x[n], or n when all are finite; vectorised. */
size_t gb_first_nonfinite(const double *x, size_t n);

#endif
