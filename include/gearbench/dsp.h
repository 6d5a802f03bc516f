/* gearbench/dsp.h — the angle domain and what follows it (docs/angle.md-3.11):
 * anti-aliased resampling of a channel at uniform shaft angles, the time synchronous
 * average, the order spectrum, the mesh-order index, normalisation, and the check-1 /
 * check-2 comparisons, on arrays (the chain over recordings is gearbench/chain.h).
 * Processors follow plan/execute: create validates and allocates (and plans FFTW),
 * execute never allocates and may run concurrently on different objects. */
#ifndef GEARBENCH_DSP_H
#define GEARBENCH_DSP_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/tach.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- angle-domain resampler ------------------------------------------------------ */
typedef struct gb_resampler gb_resampler;

/* Plan the resampling of signals of n_in (>= 4) samples at fs (Hz, from t = 0) at the
 * times t_query[n_out] (s, ascending, within [0, (n_in - 1) / fs]; usually from
 * gb_tach_angle_grid). t_query is kept, not copied: it must stay allocated and
 * unchanged until gb_resampler_destroy (execute plans each query's kernel position
 * and phase from it as it gets there, which is cheaper than storing a plan).
 * cutoff_hz > 0 low-passes the signal first with a linear-phase Kaiser FIR applied
 * with zero delay: flat (ripple 1e-5) to cutoff_hz, 100 dB down from cutoff_hz / 0.9
 * (S/2 orders at the lowest speed for the cut-off of gb_resampler_cutoff), so that no
 * order above S/2 aliases. cutoff_hz <= 0 or >= 0.45 fs: no anti-alias filter (nothing
 * in the sampled band can alias then).
 * The interpolation is band-limited (y upsampled by 2 through the same FFT pass, then
 * a 16-tap windowed sinc): measured, a tone read at arbitrary times is within 2.3e-5
 * of its amplitude up to min(cutoff_hz, 0.45 fs), i.e. 0.9 of Nyquist, and order
 * amplitudes of a TSA within 1e-5 (docs/angle.md); the stop band leaves
 * less than 1e-5. The filtering and interpolation run in single precision on the signal
 * minus a per-block offset (added back in double): rounding costs 6e-8 of the signal's
 * excursion within one FFT block (4096 samples for the usual filters), not of its
 * absolute level; the TSA is summed in double.
 * Near the ends (within gb_resampler_margin) the signal is extended by reflection and
 * the output is less accurate. NULL on error (GB_EINVAL: bad rate, n_in, cut-off or
 * a time out of range / not ascending; GB_ENOMEM). Thread-safe: FFTW planning is
 * serialised inside the library. */
GB_API gb_resampler *gb_resampler_create(double fs, size_t n_in, const double *t_query, size_t n_out,
                                  double cutoff_hz);
/* y[n_out] from x[n_in] (x, y must not overlap); GB_EDATA on NaN/Inf in x (message
 * names the sample). Never allocates; concurrent calls need different resamplers. */
GB_API int gb_resampler_execute(gb_resampler *rs, const double *x, double *y);
/* The TSA of the resampled signal without storing it: tsa[S] as gb_tsa_compute would
 * give from gb_resampler_execute's y (the same bits), for n_out a whole number of
 * revolutions of S samples (GB_EINVAL otherwise). Saves the n_out-sample buffer.
 * GB_EDATA on NaN/Inf in x. Never allocates. */
GB_API int gb_resampler_execute_tsa(gb_resampler *rs, const double *x, size_t samples_per_rev,
                             double *tsa);
/* The TSAs of several channels of this rate and length at once: tsa[c][S] from x[c],
 * c < n_channels, each the same bits as gb_resampler_execute_tsa on x[c] alone. Every
 * query's interpolation weights are formed once for all the channels, which is what
 * makes it faster than one channel at a time. Allocates one 2x-grid buffer per channel
 * (about 64 KB; GB_ENOMEM). GB_EDATA on NaN/Inf, with *failed (may be NULL) set to the
 * channel at fault; GB_EINVAL as gb_resampler_execute_tsa or for a NULL channel. */
GB_API int gb_resampler_execute_tsa_many(gb_resampler *rs, const double *const *x, size_t n_channels,
                                  size_t samples_per_rev, double *const *tsa, size_t *failed);
GB_API void gb_resampler_destroy(gb_resampler *rs);

/* A time-domain anti-alias cut-off (Hz) for S samples per revolution at the lowest
 * speed seen (rev/s): 0.45 * S * min_rev_per_s, i.e. a margin below S/2 orders. 0 when
 * min_rev_per_s is not positive and finite (no filter). Right at one steady speed only:
 * an order k passes while k times the speed stays below it, so over a speed range of
 * r:1 the orders above 0.45 S / r are lost. gb_chain_run no longer uses it (it filters
 * in orders, docs/angle.md); kept for direct use of the resampler. */
GB_API double gb_resampler_cutoff(size_t samples_per_rev, double min_rev_per_s);

/* Seconds of signal the resampler needs on each side of a query time for full
 * accuracy at fs with this cut-off (filter + interpolator support): the margin to
 * give gb_tach_angle_grid. NAN (and a message) for a bad fs or cut-off. */
GB_API double gb_resampler_margin(double fs, double cutoff_hz);

/* ---- the streamed order-domain anti-alias filter (docs/angle.md) ------------------- */
typedef struct gb_order_filter gb_order_filter;
/* Receives the next n outputs of every channel, y[c][n] (valid during the call only);
 * a non-GB_OK return stops the filter with that error. */
typedef int (*gb_order_filter_sink)(void *ctx, const double *const *y, size_t n);
/* A signal of M = fine_per_rev points per revolution low-passed at S/2 orders and read
 * at S = samples_per_rev per revolution (S even >= 4, S < M <= 2^24), n_channels
 * (1 .. 4096) in lock-step, n_out outputs in all, handed to sink in blocks. Two fixed
 * linear-phase Kaiser kernels (160 dB): an FIR at the fine rate, flat (ripple 1e-8)
 * to S/2 - 1 orders and 160 dB down from S/2 orders, by overlap-save; then a windowed
 * sinc read at the S-per-revolution angles. Output j is the filtered input at position
 * lead + j M / S (lead = gb_order_filter_lead): give lead points before the signal
 * and lead after it (the chain gives the signal's other end: periodic over whole
 * revolutions). The output depends on the input only, not on how it is cut into
 * pushes (to rounding). Memory O(M) per channel: about 12 revolutions of fine points
 * (40 N doubles for the FFT block N ~ 4 x 10.6 M), independent of n_out. NULL on
 * GB_EINVAL / GB_ENOMEM. Plans FFTW (thread-safe). */
GB_API gb_order_filter *gb_order_filter_create(size_t fine_per_rev, size_t samples_per_rev,
                                               size_t n_channels, size_t n_out,
                                               gb_order_filter_sink sink, void *ctx);
/* The lead (fine points) gb_order_filter_create(M, S, ...) needs on each side: the
 * FIR's half-length (about 5.3 M) plus the interpolator's (28 taps at M = 1.25 S);
 * 0 for sizes create refuses. */
GB_API size_t gb_order_filter_lead(size_t fine_per_rev, size_t samples_per_rev);
/* lead; *fir and *interp (may be NULL) receive the two half-lengths */
GB_API size_t gb_order_filter_half_lengths(const gb_order_filter *f, size_t *fir, size_t *interp);
/* The next n points of every channel, x[c][n]. Outputs go to the sink as soon as their
 * support is in. GB_EDATA on NaN/Inf (the message names channel and sample); the
 * sink's error. */
GB_API int gb_order_filter_push(gb_order_filter *f, const double *const *x, size_t n);
/* After the last push (2 lead + floor((n_out - 1) M / S) + 1 points at least, else
 * GB_EINVAL): the remaining outputs to the sink. */
GB_API int gb_order_filter_finish(gb_order_filter *f);
GB_API void gb_order_filter_destroy(gb_order_filter *f);

/* ---- TSA and orders ----------------------------------------------------------------- */
/* tsa[S] = mean over revolutions of y[r*S + j], y[revolutions * S], S >= 1; tsa must
 * not overlap y. GB_EINVAL for 0 sizes or an overflowing product, GB_EDATA when the
 * result is not finite (NaN/Inf in y). Never allocates; thread-safe. */
GB_API int gb_tsa_compute(const double *y, size_t revolutions, size_t samples_per_rev, double *tsa);

typedef struct gb_orders gb_orders;
/* FFTW r2c plan for S-sample TSAs (S even, in [4, 2^30]; GB_EINVAL otherwise);
 * FFTW_ESTIMATE, so results are reproducible bit for bit. Thread-safe (planning is
 * serialised inside the library). */
GB_API gb_orders *gb_orders_create(size_t samples_per_rev);
/* amplitude[S/2]: single-sided peak amplitudes, amplitude[0] = mean (signed),
 * amplitude[k] = A for A cos(k theta + phi), 1 <= k < S/2 (the Nyquist order S/2 is
 * not reported). phase[S/2] (rad, (-pi, pi], phase[k] = phi; phase[0] = 0; may be
 * NULL). GB_EDATA on NaN/Inf in tsa. Never allocates. */
GB_API int gb_orders_execute(gb_orders *o, const double *tsa, double *amplitude, double *phase);
GB_API void gb_orders_destroy(gb_orders *o);

/* ---- normalisation and comparisons ------------------------------------------------ */
/* out[i] = x[i] / max_i |x[i]| (docs/angle.md; out may be x); GB_EINVAL for n = 0, GB_EDATA
 * when all are zero or any is not finite. */
GB_API int gb_normalize_max(const double *x, size_t n, double *out);

/* The continuous circular shift tau (samples) that maximises C(tau) = sum_{k=1..K}
 * Re(P_k e^{i 2 pi k tau / S}), P_k = cross[2(k-1)] + i cross[2(k-1)+1] the cross
 * spectrum E_k conj(N_k) of two signals of S samples per period: Newton on C' = 0 from
 * tau0 (the best whole sample), at most 8 steps of at most one sample each; tau0 when
 * C'' >= 0 there. Used by check 1 (gb_shape_compare) and the fit's alignment. */
GB_API double gb_shift_refine(const double *cross, size_t K, size_t S, double tau0);

/* Check 1: shape of two TSAs of one length n >= 2. Each is made zero-mean and scaled
 * to unit peak (max |x| = 1); the circular shift of `num` maximising their circular
 * cross-correlation aligns them, continuously: the correlation by FFT on a grid of 1/8
 * sample, gb_shift_refine from each of its 8 highest local maxima, the largest taken
 * (among equal maxima, a shape periodic within the revolution, the smallest |shift|),
 * and num shifted by it band-limited in orders: aligned[j] = num_n(j - shift). */
typedef struct gb_shape_metrics {
    double correlation;   /* Pearson coefficient after alignment, [-1, 1] */
    double nrmse;         /* rms(exp_n - num_n) / (max(exp_n) - min(exp_n)) after alignment */
    double shift_deg;     /* shift applied to num, (-180, 180] degrees of the reference shaft */
    size_t shift_samples; /* the same to the nearest whole sample, [0, n) */
} gb_shape_metrics;
/* aligned_num[n] (may be NULL) receives num normalised and shifted. GB_EDATA when a
 * TSA is constant or not finite, GB_EINVAL for n < 2. Allocates and plans FFTW
 * (FFTW_ESTIMATE; planning is serialised inside the library): thread-safe. */
GB_API int gb_shape_compare(const double *exp, const double *num, size_t n, gb_shape_metrics *m,
                     double *aligned_num);

/* Check 2: two series of n >= 1 indices (over speed or torque, in test order), each
 * normalised by its max |x| (gb_normalize_max; its errors, prefixed). A change
 * smaller than 1e-12 (normalised) counts as flat, sign 0. */
typedef struct gb_trend_metrics {
    double agreement;        /* fraction of successive changes with the same sign
                                (-1, 0, +1), [0, 1]; NAN when n = 1 */
    double max_difference;   /* max |exp_n - num_n| */
    int exp_rising, num_rising; /* 1 if every successive change is > 0 (0 when n = 1) */
} gb_trend_metrics;
GB_API int gb_trend_compare(const double *exp, const double *num, size_t n, gb_trend_metrics *m);

#ifdef __cplusplus
}
#endif
#endif
