/* Helpers shared by the angle-domain files of src/dsp (not a public interface). */
#ifndef GB_DSP_INTERNAL_H
#define GB_DSP_INTERNAL_H

#include <stddef.h>

/* Index of the first NaN/Inf in x[n], or n when all are finite; vectorised. */
size_t gb_first_nonfinite(const double *x, size_t n);

/* Modified Bessel I0(x) and I1(x)/x by their power series (|x| <= 40 used): the
 * Kaiser windows of the resampler, the edge kernel and the pulse synthesis
 * (src/dsp/theta_curve.c). */
double gb_bessel_i0(double x);
double gb_bessel_i1_over_x(double x);

#endif
