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
/* The Kaiser window of half-width half_width and shape beta at tau (0 outside
 * (-half_width, half_width)), and sin(pi x) / (pi x) (1 at 0): the windowed sincs of the
 * resampler and the order filter (theta_curve.c). */
double gb_kaiser(double tau, double half_width, double beta);
double gb_sinc(double x);
double gb_bessel_i1_over_x(double x);

/* Query times made on demand: fill t[count] with the times of queries first ..
 * first + count - 1 (ascending, the same values whenever asked); GB_OK or an error
 * code with its message set. */
typedef int (*gb_query_fill)(void *ctx, size_t first, size_t count, double *t);

/* gb_resampler_create for n_out queries whose times come from fill, a window of 4096
 * at a time, instead of an array (the chain's fine angle grid: no O(n_out) buffer).
 * t_first and t_last: the first and last query times (the plan's origin and range
 * check). Execution is the same, with the same bits as gb_resampler_create on the
 * array fill gives; a failing fill fails the execution with its error. */
gb_resampler *gb_resampler_create_filled(double fs, size_t n_in, size_t n_out, double t_first,
                                         double t_last, gb_query_fill fill, void *ctx,
                                         double cutoff_hz);

/* The resampler on channels given as sample sources (whole in memory or read piece by
 * piece, src[c].length = the plan's n_in): S = samples_per_rev > 0 puts the TSA of
 * channel c into y[c][S] (as gb_resampler_execute_tsa_many, the same bits), S = 0 the
 * resampled signal y[c][n_out] (as gb_resampler_execute). Every query's weights are
 * formed once for all channels. GB_EDATA on NaN/Inf (*failed = the channel, when not
 * NULL), a source's read error as it reported it (*failed = n_channels), GB_EINVAL,
 * GB_ENOMEM. */
int gb_resampler_run_sources(gb_resampler *rs, const gb_sample_source *src, size_t n_channels,
                             size_t samples_per_rev, double *const *y, size_t *failed);

/* The resampled signals handed over as they are made: buf[c] holds cap (>= 64)
 * outputs; sink(ctx, first, count, buf) receives queries first .. first + count - 1 of
 * every channel in buf[c][0 .. count) (the same bits as gb_resampler_run_sources with
 * S = 0 gives), in order; a non-GB_OK return stops the run with that error (*failed =
 * n_channels). Errors otherwise as gb_resampler_run_sources. */
typedef int (*gb_resampler_sink)(void *ctx, size_t first, size_t count, double *const *buf);
int gb_resampler_run_sink(gb_resampler *rs, const gb_sample_source *src, size_t n_channels,
                          double *const *buf, size_t cap, gb_resampler_sink sink, void *ctx,
                          size_t *failed);

#endif
