/* gearbench/ordertrack.h — order tracking on arrays (docs/ordertrack.md): computed order
 * tracking of chosen orders (integer or fractional) on an angle-domain signal, window
 * by window, and the second-generation Vold-Kalman order filter of several orders at
 * once on time samples. The run over a recording (the tach, the angle domain, every
 * channel) is gb_ordertrack_run in gearbench/chain.h.
 * Angles in rad, times in s, frequencies in Hz. Every function validates its
 * arguments, returns a gb_status code (constructors: NULL) and records a message with
 * gb_error_set; none prints. */
#ifndef GEARBENCH_ORDERTRACK_H
#define GEARBENCH_ORDERTRACK_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- computed order tracking (docs/ordertrack.md "Computed order tracking") --------- */
typedef struct gb_cot_options {
    size_t window_revs;   /* W: whole revolutions per analysis window, [1, 65536]; default 8 */
    size_t hop_revs;      /* revolutions from one window's start to the next, [1, W];
                             default W / 2 (50 % overlap; 1 when W = 1) */
} gb_cot_options;

GB_API void gb_cot_options_init(gb_cot_options *opt);

/* Number of analysis windows over `revolutions` whole revolutions: windows w = 0, 1, ...
 * start at revolution w * hop and end W revolutions later, as many as fit (0 when
 * revolutions < W). GB_EINVAL for bad options. */
GB_API int gb_cot_window_count(size_t revolutions, const gb_cot_options *opt, size_t *n_windows);

/* The amplitude and phase of each order k = orders[j] (> 0, < S/2; integer or
 * fractional) in every analysis window of the angle-domain signal y[revolutions * S]
 * (S samples per revolution, y[i] at the angle theta_i = 2 pi i / S from the signal's
 * first angle): the Hann-windowed DFT evaluated at the exact order,
 *     X = sum_{n < N} w_n y[i0 + n] exp(-i k theta_{i0 + n}),  N = W S,
 *     w_n = (1 - cos(2 pi n / N)) / 2 (periodic Hann, sum w_n = N / 2),
 * amplitude = 2 |X| / (N / 2) (single-sided peak: A cos(k theta + phi) gives A, in y's
 * unit), phase = arg X (rad, (-pi, pi]: phi, relative to the signal's first angle, so
 * comparable between windows, orders and channels). Over W whole revolutions an
 * integer order leaks nothing into another integer order (W >= 2); a component Delta
 * orders from k leaks by the Hann kernel at Delta W bins (below 1e-3 of its amplitude
 * for Delta W >= 7). amplitude[w * n_orders + j], phase likewise (phase may be NULL),
 * w < gb_cot_window_count. GB_EINVAL for bad sizes or orders, GB_EDATA for NaN/Inf in
 * y. Allocates N complex weights per order; thread-safe. */
GB_API int gb_cot_track(const double *y, size_t revolutions, size_t samples_per_rev,
                        const double *orders, size_t n_orders, const gb_cot_options *opt,
                        double *amplitude, double *phase);

/* The time and speed of each window from the grid's times t_query[revolutions * S]
 * (s, ascending: the time of each angle sample): time_s[w] = the time of the window's
 * centre angle (sample c = i0 + N / 2), rpm[w] = the speed over the revolution centred
 * there, 60 / (t_query[c + S/2] - t_query[c - S/2]) (W = 1: over S - 2 samples). Either output may be NULL. GB_EINVAL for bad
 * sizes or times that do not ascend over a window. */
GB_API int gb_cot_window_times(const double *t_query, size_t revolutions, size_t samples_per_rev,
                               const gb_cot_options *opt, double *time_s, double *rpm);

/* ---- the Vold-Kalman order filter (docs/ordertrack.md "Vold-Kalman") ---------------- */
typedef enum gb_vk_bandwidth_unit {
    GB_VK_HZ = 0,        /* bandwidth in Hz, the same at every sample */
    GB_VK_PERCENT = 1    /* bandwidth in percent of each order's instantaneous frequency */
} gb_vk_bandwidth_unit;

typedef struct gb_vk_options {
    double bandwidth;            /* the -3 dB full width of each order's pass band, > 0
                                    (Hz or %, by unit); default 2 Hz */
    gb_vk_bandwidth_unit unit;   /* default GB_VK_HZ */
    int filter_order;            /* p, the order of the structural difference equation
                                    (the filter's poles), 1..3; default 1. The normal
                                    equations' condition grows as (fs / bandwidth)^(2 p):
                                    create refuses a Hz bandwidth below the numerical
                                    limit (0.0049 Hz for p = 1, 8.98 Hz for p = 2, 110 Hz
                                    for p = 3 at 25.6 kHz; proportional to fs), and a
                                    percent bandwidth is never narrower than it */
} gb_vk_options;

GB_API void gb_vk_options_init(gb_vk_options *opt);

/* r^2, the weight of the structural equation for a -3 dB full bandwidth of bw_hz at fs:
 * (sqrt 2 - 1) / (2 sin(pi bw_hz / (2 fs)))^(2 p), so that a stationary tone Delta f
 * from the order comes out scaled by H = 1 / (1 + r^2 (2 sin(pi Delta f / fs))^(2 p)):
 * 1 / sqrt 2 at Delta f = bw_hz / 2. NAN for bw_hz <= 0, bw_hz >= fs or p outside 1..3. */
GB_API double gb_vk_weight(double bw_hz, double fs, int filter_order);

typedef struct gb_vold_kalman gb_vold_kalman;

/* Plan the coupled filter of n_orders (K >= 1) orders over n (>= 2 p + 1) samples at fs:
 * theta[k][n] is order k's phase (rad) at each sample time (k times the shaft angle,
 * or any smooth phase: two shafts' orders may cross). The model, for the complex
 * envelopes x_k(t_i):
 *   data:        y_i = sum_k x_k(i) exp(i theta_k(i)) + eta_i
 *   structural:  r_k(i) nabla^p x_k(i) = eps_k(i)   (nabla the backward difference)
 * and the least-squares solution of both, (sum_k r_k^2 (nabla^p)^H nabla^p + C^H C) x
 * = C^H z, z = (y + i H y) / 2 the analytic half of y (H the Hilbert transform, by FFT
 * over the whole signal: no negative-frequency image in the data equation, so the
 * envelopes hold down to low speed; its circular wrap disturbs the first and last few
 * hundred samples by about 1e-3 of the amplitude, less than the filter's own start), a Hermitian positive definite banded system whose unknowns are interleaved
 * (sample-major, K per sample: bandwidth K p), factored here once (p = 1: the block
 * Cholesky of docs/ordertrack.md "The block form"; p = 2, 3: LAPACK zpbtrf) for
 * every signal of these phases. r_k(i) from the bandwidth (gb_vk_weight); in percent,
 * from order k's frequency (theta_k(i + 1) - theta_k(i - 1)) fs / (4 pi) at sample i.
 * The order's waveform is 2 Re(x_k exp(i theta_k)), its amplitude (single-sided peak)
 * 2 |x_k|. theta is kept, not copied: the K arrays must stay allocated and unchanged
 * until gb_vold_kalman_destroy (execute forms the phasors from them). Memory for the factor:
 * p = 1, 8 K^2 n bytes (+ 8 K n for percent bandwidths: 72 B per sample for three
 * orders); p = 2, 3, 16 K (K p + 1) n bytes. GB_EINVAL (sizes, options, theta not finite, an order whose
 * frequency reaches fs / 2 anywhere, naming it), GB_EDATA when the factorisation fails
 * (not positive definite in floating point: a bandwidth too narrow for fs; the message
 * says so), GB_ENOMEM. Thread-safe. */
GB_API gb_vold_kalman *gb_vold_kalman_create(const double *const *theta, size_t n_orders, size_t n,
                                             double fs, const gb_vk_options *opt);
GB_API void gb_vold_kalman_destroy(gb_vold_kalman *vk);   /* NULL: no-op */
GB_API size_t gb_vold_kalman_orders(const gb_vold_kalman *vk);
GB_API size_t gb_vold_kalman_length(const gb_vold_kalman *vk);

/* Filter one signal y[n] (the plan's n samples): for each order k, any output that is
 * not NULL: envelope[k][2 n] the complex envelope x_k (re, im interleaved), amplitude
 * [k][n] = 2 |x_k|, phase[k][n] = arg x_k (rad: the phase of A cos(theta_k + phi)),
 * waveform[k][n] = 2 Re(x_k exp(i theta_k)) (y's unit). Any of the four arrays of
 * pointers may be NULL. GB_EDATA for NaN/Inf in y (naming the sample). Allocates the
 * right-hand side and the analytic signal (16 (K + 1) n bytes); may run concurrently on one plan (the factor is only
 * read), and each signal's result is the same whatever else runs. */
GB_API int gb_vold_kalman_execute(const gb_vold_kalman *vk, const double *y, double *const *envelope,
                                  double *const *amplitude, double *const *phase,
                                  double *const *waveform);

#ifdef __cplusplus
}
#endif
#endif
