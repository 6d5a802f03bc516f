/* Helpers shared by the angle-domain files of src/dsp (not a public interface). */
#ifndef GB_DSP_INTERNAL_H
#define GB_DSP_INTERNAL_H

#include "../common/sample_source.h"
#include "gearbench/dsp.h"

#include <stddef.h>

/* Index of the first NaN/Inf in x[n], or n when all are finite; vectorised. */
size_t gb_first_nonfinite(const double *x, size_t n);

/* Modified Bessel I0(x) and I1(x)/x by their power series (|x| <= 40 used): the
 * Kaiser windows of the resampler, the edge kernel and the pulse synthesis
 * (src/dsp/theta_curve.c). */
double gb_bessel_i0(double x);
double gb_bessel_i1_over_x(double x);

/* The resampler on channels given as sample sources (whole in memory or read piece by
 * piece, src[c].length = the plan's n_in): S = samples_per_rev > 0 puts the TSA of
 * channel c into y[c][S] (as gb_resampler_execute_tsa_many, the same bits), S = 0 the
 * resampled signal y[c][n_out] (as gb_resampler_execute). Every query's weights are
 * formed once for all channels. GB_EDATA on NaN/Inf (*failed = the channel, when not
 * NULL), a source's read error as it reported it (*failed = n_channels), GB_EINVAL,
 * GB_ENOMEM. */
int gb_resampler_run_sources(gb_resampler *rs, const gb_sample_source *src, size_t n_channels,
                             size_t samples_per_rev, double *const *y, size_t *failed);

#endif
