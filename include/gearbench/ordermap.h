/* gearbench/ordermap.h — maps over changing speed on arrays (docs/orders.md): the
 * rpm-order map of an angle-domain signal (frames of a whole number W of revolutions,
 * order resolution 1/W) and the rpm-frequency map (waterfall) of a time signal (frames
 * of N samples, each with the shaft speed at its centre). Each frame is Hann-windowed
 * and transformed (FFTW r2c, FFTW_ESTIMATE: reproducible bit for bit); its lines are
 * single-sided PEAK amplitudes in the signal's unit (A cos(k theta + phi) gives A at
 * order k when k W is whole), the Hann coherent gain 1/2 corrected; the frames of one
 * speed bin are POWER averaged: sqrt(mean of the squared amplitudes).
 * Plan/execute: gb_ordermap_create validates, places the frames, sorts them into speed
 * bins and plans the FFT; gb_ordermap_execute never allocates and may run concurrently
 * on one map with different work objects (one per thread). The recording-level run is
 * gearbench/ordermap_run.h. */
#ifndef GEARBENCH_ORDERMAP_H
#define GEARBENCH_ORDERMAP_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_ordermap_options {
    size_t samples_per_rev;   /* S, even, >= 4 */
    size_t window_revs;       /* W >= 1: a frame is W S samples, the order resolution 1/W;
                                 default 4 (0.25 orders) */
    double overlap;           /* of successive frames, [0, 0.95]; default 0.5. The hop is
                                 round(W S (1 - overlap)) samples, at least 1 */
    double orders_max;        /* the order axis: j / W for j = 0 .. floor(orders_max W),
                                 0 < orders_max < S/2; default 50 */
    double rpm_step;          /* speed bin width, rpm, >= 0; bin b holds the frames of
                                 rpm in [(b - 1/2) step, (b + 1/2) step), centre b step.
                                 0: automatic, the larger of (max - min)/50 and the
                                 median change from one frame to the next, rounded up
                                 to 1, 2 or 5 times a power of ten, at least 1 rpm */
} gb_ordermap_options;

GB_API void gb_ordermap_options_init(gb_ordermap_options *opt);

/* The rpm-frequency map: frames of the time signal itself. */
typedef struct gb_freqmap_options {
    double fs;                /* Hz, > 0 */
    size_t frame;             /* N samples per frame, even, >= 4: resolution fs / N Hz */
    double overlap;           /* as above; default 0.5 */
    double max_frequency_hz;  /* the axis j fs / N, j = 0 .. floor(max N / fs) and at most
                                 N/2; <= 0 or above fs/2: up to fs/2 */
    double rpm_step;          /* as above */
} gb_freqmap_options;

GB_API void gb_freqmap_options_init(gb_freqmap_options *opt);

typedef struct gb_ordermap gb_ordermap;
typedef struct gb_ordermap_work gb_ordermap_work;

/* The frames of an order map over R = revolutions whole revolutions of S samples: frame
 * f covers samples [f hop, f hop + W S), every frame that fits (the last samples may be
 * left out); hop = round(W S (1 - overlap)), at least 1 (may be NULL). 0 when R < W or
 * the options are bad. */
GB_API size_t gb_ordermap_frame_count(const gb_ordermap_options *opt, size_t revolutions, size_t *hop);
/* The order map of angle-domain signals of R = revolutions whole revolutions of S
 * samples; frame_rpm[n_frames] (> 0, finite; n_frames = gb_ordermap_frame_count) each
 * frame's speed, placing it in its bin: the caller's mean over the frame, 60 W / (the
 * time of its last angle + 1/S revolution - the time of its first) rpm, is what
 * gb_ordermap_run gives. GB_EINVAL: NULL, S odd or < 4, W = 0, W S > 2^30, overlap or
 * orders_max out of range, rpm_step < 0 or not finite, a bad speed or count; GB_EDATA:
 * R < W (not one frame: the message names R and W). NULL on error. Planning is
 * serialised inside the library (thread-safe). */
GB_API gb_ordermap *gb_ordermap_create(const gb_ordermap_options *opt, size_t revolutions,
                                       const double *frame_rpm, size_t n_frames);
/* The rpm-frequency map of signals of n samples at opt->fs. The frames are
 * gb_freqmap_frame_count(opt, n) of N samples, frame f from sample f hop; frame_rpm[f]
 * (> 0, finite; the caller's speed at the frame's centre, (f hop + N/2) / fs s from the
 * first sample) places it. GB_EINVAL for bad options or speeds, GB_EDATA when n < N. */
GB_API gb_ordermap *gb_ordermap_create_frequency(const gb_freqmap_options *opt, size_t n,
                                                 const double *frame_rpm, size_t n_frames);
/* Frames of the frequency map for n samples, and the hop (samples; may be NULL);
 * 0 when n < N or the options are bad. */
GB_API size_t gb_freqmap_frame_count(const gb_freqmap_options *opt, size_t n, size_t *hop);

/* What the map is made of (views owned by m, valid until destroy; any pointer may be
 * NULL). Axis: n_lines values, orders (1/W apart) or Hz (fs/N apart). Speed bins:
 * n_bins non-empty bins, rpm[b] their centres ascending, frames[b] how many frames each
 * averages (>= 1). Frames: n_frames, frame_rpm[f] each frame's speed. */
GB_API void gb_ordermap_axis(const gb_ordermap *m, size_t *n_lines, const double **axis);
GB_API void gb_ordermap_bins(const gb_ordermap *m, size_t *n_bins, const double **rpm,
                             const size_t **frames, double *rpm_step);
GB_API void gb_ordermap_frames(const gb_ordermap *m, size_t *n_frames, const double **frame_rpm,
                               size_t *frame_len, size_t *hop);
/* The samples the map reads: R S (orders) or n (frequency). */
GB_API size_t gb_ordermap_input_length(const gb_ordermap *m);

/* Work buffers for one thread (fftw_malloc'd, aligned as the plan). NULL on GB_ENOMEM. */
GB_API gb_ordermap_work *gb_ordermap_work_create(const gb_ordermap *m);
GB_API void gb_ordermap_work_destroy(gb_ordermap_work *w);   /* NULL: no-op */

/* amplitude[n_bins n_lines] (row b = speed bin b, column j = line j) from
 * y[gb_ordermap_input_length(m)]: each frame's Hann-windowed spectrum as peak
 * amplitudes (line 0: |mean|, a line at the frame's Nyquist: |X| / sum w), the frames
 * of a bin power averaged. GB_EDATA on NaN/Inf in y (naming the sample), GB_EINVAL for
 * NULL or a work object of another map. Never allocates; the same bits whatever thread
 * runs it; concurrent calls need different work objects. */
GB_API int gb_ordermap_execute(const gb_ordermap *m, gb_ordermap_work *w, const double *y,
                               double *amplitude);
/* Frames first .. first + count - 1 alone, unbinned: power[i n_lines + j] = the squared
 * peak amplitude of line j of frame first + i, from y holding the map's input from frame
 * `first`'s first sample on ((count - 1) hop + frame samples of them). For maps whose
 * frames are read from grids of different densities (gb_ordermap_run: the grid follows
 * the speed); the averaging is then the caller's. GB_EDATA on NaN/Inf, GB_EINVAL for a
 * range beyond the frames. Never allocates. */
GB_API int gb_ordermap_execute_frames(const gb_ordermap *m, gb_ordermap_work *w, const double *y, size_t first,
                                      size_t count, double *power);
/* The bin (row) of each frame: frame_bin[n_frames], NULL for a NULL map. */
GB_API const size_t *gb_ordermap_frame_bins(const gb_ordermap *m);
GB_API void gb_ordermap_destroy(gb_ordermap *m);   /* NULL: no-op */

#ifdef __cplusplus
}
#endif
#endif
