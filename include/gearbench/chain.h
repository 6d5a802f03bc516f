/* gearbench/chain.h — the measurement chain over recordings (docs/tach.md, docs/angle.md,
 * docs/design.md): the layer above the arrays of dsp.h / tach.h and the recordings of
 * recording.h. gb_chain_run / _run_file: reference tach -> IAS -> angle grid -> every
 * selected channel anti-aliased in orders -> TSA -> orders -> mesh-order index, the same
 * way for bench and model recordings. gb_te_run: the one transmission-error pipeline
 * (the `te` command and validation): speed ratio check, analysis window, Eq. 22 on the
 * worm's angle grid, TSA, orders, index, tape warnings. gb_tach_from_file_pulses: a tach
 * read from a file a window at a time. */
#ifndef GEARBENCH_CHAIN_H
#define GEARBENCH_CHAIN_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/dsp.h"
#include "gearbench/ordertrack.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the measurement chain on a recording -------------------------------------------- */
/* What the chain's reference channel holds. */
typedef enum gb_tach_source {
    GB_TACH_PULSES = 0,  /* a sampled pulse train (gb_tach_from_pulses) */
    GB_TACH_EDGES = 1,   /* edge times in s (gb_tach_from_edges) */
    GB_TACH_ANGLE = 2    /* a cumulative shaft angle (gb_tach_from_angle) */
} gb_tach_source;

typedef struct gb_chain_options {
    const char *tach;            /* reference channel name (what it holds: tach_source) */
    gb_tach_options tach_opt;    /* ppr etc.; ppr 0 = take the channel's ppr attribute
                                    (an angle channel without one: 64 spline knots per
                                    revolution); the pulse check applies to pulses and
                                    edge lists, not to an angle channel */
    size_t samples_per_rev;      /* S, even, default 1024 */
    size_t mesh_order;           /* index order: Z_w for worm revolutions; default 1 */
    const char *const *channels; /* channels to process, NULL = all but pulse channels */
    size_t n_channels;
    int keep_angle_signals;      /* keep the resampled signals in the result */
    int drop_time_grid;          /* 1: the result's t_query is NULL: the grid's times are made
                                    as the resampler reaches them (R S doubles fewer; the
                                    same TSA to the bit); ignored with keep_angle_signals */
    gb_tach_source tach_source;  /* what channel opt->tach holds; default GB_TACH_PULSES.
                                    GB_TACH_EDGES: its samples are edge times (s, from the
                                    recording's first sample, ascending; its sample rate
                                    is not used) */
    double counts_per_rev;       /* GB_TACH_ANGLE: encoder counts per revolution, 0: rad */
    double from_s, to_s;         /* analyse only the whole revolutions whose edges lie in
                                    [from_s, to_s] (s from the recording's first sample);
                                    defaults 0, INFINITY; 0 <= from_s < to_s (GB_EINVAL).
                                    Pulses: edges are detected on the samples of the span
                                    alone (what a recording cut to it gives: a fault
                                    outside does not matter); edge lists: the edges in
                                    it; an angle channel: read whole, the span picks the
                                    revolutions. Stripe 0 of an ideal tape is then the
                                    span's first edge. The revolutions chosen depend on
                                    the edges, the span and the resampler's margin at the
                                    channels' ends (a few samples), never on S */
    double max_speed_variation;  /* (max - min) / mean of the speed over one revolution
                                    (min_rpm, max_rpm of the result) over the analysed
                                    revolutions above which the chain is refused (GB_EDATA
                                    naming the speed range, --from/--to and
                                    --max-speed-variation): a fraction > 0, default 0.10,
                                    for a TSA, which needs a steady speed. INFINITY: no
                                    limit, for the resampled signals (valid over any speed
                                    law: the anti-aliasing is in orders), as `resample`
                                    asks; the TSA is then still computed, over whatever
                                    speed the record has */
    int jobs;                    /* threads for the channels (OpenMP): 0 = one per core
                                    (default), 1 = this thread only; capped at the number
                                    of channels; inside another parallel region, 1. The
                                    result is the same to the bit whatever jobs is
                                    (docs/angle.md "Both cores") */
} gb_chain_options;

GB_API void gb_chain_options_init(gb_chain_options *opt);

typedef struct gb_chain_channel {
    char *name;
    char *unit;         /* the channel's unit, "" when unknown */
    double *tsa;        /* [S] */
    double *orders;     /* [S/2] */
    double index;       /* orders[mesh_order] */
    double *angle;      /* [revolutions * S] or NULL */
} gb_chain_channel;

typedef struct gb_chain_result {
    gb_tach *tach;              /* owned */
    double mean_rpm;
    size_t revolutions, samples_per_rev, mesh_order;
    double theta_start;         /* rad, first grid angle */
    double *t_query;            /* [revolutions * S] s; NULL with opt->drop_time_grid */
    size_t n_channels;
    gb_chain_channel *channels; /* [n_channels] */
    double first_edge_s;        /* time of the analysed revolutions' first and last tach */
    double last_edge_s;         /*   edges, s */
    double min_rpm, max_rpm;    /* the range of the speed over one revolution (a window of
                                   ppr intervals sliding edge by edge) within the analysed
                                   revolutions: what max_speed_variation judges; stripe
                                   errors of the tape do not enter it */
} gb_chain_result;

/* IAS, angle grid, anti-aliased resampling, TSA, orders and index for every selected
 * channel against the reference:
 * - the tach from channel opt->tach, of the kind opt->tach_source (gb_tach_from_pulses,
 *   _from_edges, _from_angle with opt->tach_opt; ppr 0 takes the channel's ppr
 *   attribute, GB_EINVAL when pulses or edges have none), within [from_s, to_s];
 * - the analysed revolutions: from the first edge of stripe 0 at or after
 *   max(from_s, margin) to the stripe-0 edge R revolutions later, the last at or
 *   before min(to_s, end of the shortest selected channel - margin); margin = the
 *   resampler's interpolation support at the channels' rates (1.5 ms at 25.6 kHz), so
 *   the choice never depends on S; GB_EDATA with the times when not one fits, GB_EINVAL
 *   when from_s lies beyond the recording;
 * - the IAS range over them against max_speed_variation (GB_EDATA);
 * - the anti-aliasing in orders: every selected channel (default: ppr 0 and not the
 *   tach; explicit names must exist, GB_ENOTFOUND, and be unique) is read
 *   band-limited, with no time-domain filter, on a fine grid of M >= S points per
 *   revolution (M > 0.55 fs / (0.95 slowest rev/s) + S/2 + 1, 5-smooth), where nothing
 *   the sampled signal holds folds below S/2 orders at any speed; the orders above S/2
 *   are removed there exactly, by FFT over the whole revolutions (the TSA's M points,
 *   or with keep_angle_signals the whole R M-point signal), and the signal read at S:
 *   every order below S/2 keeps its amplitude whatever the speed law (to 5e-6 measured
 *   over a 6:1 run-up, docs/angle.md). Memory: the fine grid's times are made as the
 *   resampler reaches them; keep_angle_signals holds R M doubles per channel, and
 *   about 2 R M more for the FFT of one channel, while filtering;
 * - TSA, orders, index = orders[mesh_order].
 * mean_rpm = 60 R / (last_edge_s - first_edge_s), min_rpm/max_rpm the pulse intervals'
 * IAS over the analysed revolutions. NaN/Inf in a selected channel fails with GB_EDATA
 * naming it. S even in [4, 2^24], 1 <= mesh_order < S/2, jobs >= 0 (GB_EINVAL). NULL on
 * error.
 * Parallel: the channels are shared among opt->jobs threads (each thread its own
 * resampler, order-domain decimator and order spectrum, all planned before the threads
 * start); the tach, the revolutions and the grids are made once, before. Every output
 * array has the same bits whatever jobs is. Memory: per thread, the resampler's block
 * buffers and, with keep_angle_signals, the FFT scratch of one channel (2 R M doubles).
 * Thread-safe (FFTW planning is serialised inside the library), so several chains may
 * run at once. */
GB_API gb_chain_result *gb_chain_run(const gb_recording *rec, const gb_chain_options *opt);
/* The same chain straight from a recording file, reading only what it needs: the same
 * result, to the bit, as gb_recording_read + gb_chain_run, and the same errors. No
 * channel is held whole: the others are read forward a chunk (HDF5) or a cache of
 * frames (uncompressed audio) at a time as the resampler reaches them, and channels the
 * chain does not use are not read at all; a pulse tach longer than 8 Mi samples is read
 * a window at a time for its edges (shorter ones whole, one pass), so that what grows
 * with the recording is the edge list and its spline (about 72 bytes per pulse) and,
 * unless opt->drop_time_grid, the angle grid (8 R S bytes). Measured: 82 MB for 30
 * minutes of 8 channels at 25.6 kHz, 279 MB for 2 hours (docs/io.md "Memory"). CSV and
 * compressed audio are read whole (only the channels the chain uses when opt->channels
 * names them). `ropt` (may be NULL): the
 * format and audio channel names; its channel selection must be NULL (GB_EINVAL): the
 * channels follow from `opt`. Errors: gb_recording_read's and gb_chain_run's. */
GB_API gb_chain_result *gb_chain_run_file(const char *path, const gb_read_options *ropt,
                                   const gb_chain_options *opt);
GB_API void gb_chain_result_destroy(gb_chain_result *res);

/* The resampled signals streamed (what `gearbench resample` writes, docs/angle.md "The
 * streamed filter"): the chain of gb_chain_run / gb_chain_run_file up to the fine grid
 * (keep_angle_signals and drop_time_grid ignored: nothing of length R S is held), then
 * each channel low-passed in orders by gb_order_filter (flat to S/2 - 1 orders, 160 dB
 * down from S/2; the whole revolutions extended periodically at both ends, so
 * synchronous content is exact there as in the middle) instead of the ideal FFT over
 * the whole signal, and handed over as it comes:
 * - begin(ctx, res) once, before any sample: res as the chain's result will be, but
 *   without the signals, TSAs and orders yet;
 * - samples(ctx, chan, k, y, t, n): the next n samples y[i][n] of channels chan[0..k)
 *   (indices into res->channels) and, with the first group of channels only, their
 *   times t[n] (s; else NULL). Channels of one rate and length come together; with
 *   several rates, one group after the other (a writer interleaving rows then holds a
 *   group's output). A non-GB_OK return stops the run with that error.
 * The result's channels then carry the TSA, orders and index of the streamed signals
 * (angle NULL; t_query NULL). Memory: O(M) per channel (about 12 revolutions of fine
 * points) plus the resampler's blocks; none of it grows with the recording (the edge
 * list aside). When M (as gb_chain_run chooses it) is below 1.25 S, the fine grid is
 * the next 5-smooth size at or above 1.25 S (the interpolator stays short). Runs on the
 * calling thread (opt->jobs is not used): the channels of a group share each query's
 * interpolation weights. NULL on error (gb_chain_run's, the callbacks'). */
typedef struct gb_chain_stream {
    int (*begin)(void *ctx, const gb_chain_result *res);
    int (*samples)(void *ctx, const size_t *chan, size_t k, const double *const *y,
                   const double *t, size_t n);
    void *ctx;
} gb_chain_stream;
GB_API gb_chain_result *gb_chain_stream_run(const gb_recording *rec, const gb_chain_options *opt,
                                            const gb_chain_stream *st);
GB_API gb_chain_result *gb_chain_stream_file(const char *path, const gb_read_options *ropt,
                                             const gb_chain_options *opt, const gb_chain_stream *st);


/* ---- a tach read from a recording file ---------------------------------------------- */
/* gb_tach_from_pulses (tach.h) over samples [first, first + count) of channel `channel`
 * of an opened recording file (edge times from sample `first`), read a window at a time: the same
 * tach to the bit, holding the edge list (8 bytes per pulse) instead of the channel;
 * AC-coupled pulses (levels that are not two or that drift) are read whole, as the
 * detector needs. GB_EINVAL for a range past the channel. */
struct gb_recording_file;
GB_API gb_tach *gb_tach_from_file_pulses(struct gb_recording_file *f, size_t channel, size_t first,
                                  size_t count, const gb_tach_options *opt);

/* ---- the transmission error run (docs/tach.md "The TE pipeline") --------------------- */
/* How a tach's tape geometry was handled (what the caller built it with). */
typedef enum gb_te_tape {
    GB_TE_TAPE_UNCORRECTED = 0,  /* ideal stripes assumed */
    GB_TE_TAPE_CALIBRATED = 1,   /* stripe angles from a calibration recording (tape_angles) */
    GB_TE_TAPE_CORRECTED = 2     /* corrected over the record itself (tape_correction) */
} gb_te_tape;
/* "uncorrected", "calibrated", "corrected" ("?" out of range). */
GB_API const char *gb_te_tape_name(gb_te_tape tape);

typedef struct gb_te_options {
    gb_te_geometry geom;         /* lead_angle_rad NAN or 0: from the radii (gb_worm_lead_angle) */
    size_t samples_per_rev;      /* S, even, >= 4, > 2 Z_w; default 1024 */
    double from_s, to_s;         /* only the worm revolutions whose first and last edges lie
                                    in [from_s, to_s] s; defaults 0, INFINITY */
    double max_ratio_error;      /* |measured worm/gear speed ratio / (Z_g/Z_w) - 1| above
                                    which the run is refused (GB_EDATA); default 0.01;
                                    INFINITY: not checked */
    const char *worm_name, *gear_name; /* the tachs' channel names, for messages (not NULL) */
    gb_te_tape worm_tape, gear_tape;   /* how each tape was handled (reported, and what the
                                          tape warning looks at) */
    int worm_tape_check, gear_tape_check; /* 1: a tape left uncorrected has its own stripe
                                          errors estimated from this record and named in a
                                          warning when they are >10 % of the TE (pulse
                                          tachs; default 0) */
    int drop_signal;             /* 1: the result's te and t_query are NULL; the TE is made a
                                    block of revolutions at a time and only its TSA kept
                                    (memory independent of the record's length; the same
                                    tsa, orders, index and mean_rpm to the bit; the grid
                                    and Eq. 22 computed twice). Default 0 */
} gb_te_options;

GB_API void gb_te_options_init(gb_te_options *opt);

typedef struct gb_te_result {
    size_t revolutions, samples_per_rev, mesh_order;   /* R, S, Z_w */
    double theta_start;          /* rad, the worm angle of the grid's first point (stripe 0) */
    double *te;                  /* [R S] m, the TE on the grid, least-squares line removed
                                    (NULL with drop_signal) */
    double *t_query;             /* [R S] s, the grid's times (NULL with drop_signal) */
    double *tsa;                 /* [S] m, the TE's TSA over the R worm revolutions */
    double *orders;              /* [S/2] m, amplitude per worm order */
    double index;                /* orders[mesh_order], m */
    double mean_rpm;             /* the worm over the grid: 60 (R S - 1)/S / (t_last - t_first) */
    double gear_mean_rpm;        /* the gear tach's mean over its record */
    double speed_ratio;          /* measured worm/gear (mean rpm of the two tachs) */
    double lead_angle_rad;       /* the lambda used */
    double first_edge_s, last_edge_s; /* the worm edges that open and close the R revolutions */
    gb_te_tape worm_tape, gear_tape;  /* as given */
    size_t missing, extra;       /* both tachs' pulse check: pulses inserted / removed */
    int n_warnings;              /* 0..2: warnings[i], one per uncorrected tape at fault */
    char warnings[2][1024];
} gb_te_result;

/* The transmission error of two built tachs (gb_tach_from_* with the caller's pulse
 * check and tapes): the worm (reference) and the gear.
 * 1. speed ratio: gb_tach_mean_rpm(worm) / gb_tach_mean_rpm(gear) must be within
 *    max_ratio_error of Z_g / Z_w (GB_EDATA, "the tachs look swapped" for the inverse);
 * 2. window (docs/tach.md): the worm's angle grid of S points per revolution from a
 *    stripe-0 edge of the worm tape, kept m = max(0, t_gear_first, t_worm_last -
 *    t_gear_last) s from both ends of the worm's edges (gb_tach_angle_grid; so the whole
 *    grid lies within both tachs' edges), then the whole revolutions whose first and last
 *    edges lie in [from_s, to_s] (GB_EDATA naming the span when none does); the choice
 *    depends on the edge times only, never on S;
 * 3. gb_te_compute on the grid, gb_tsa_compute over the R revolutions, the orders and
 *    the index at Z_w;
 * 4. the tape warnings asked for.
 * Errors (NULL): GB_EINVAL (NULL argument, S, geometry), GB_EDATA (ratio, window),
 * GB_ENOMEM. Memory: the grid's times and the TE, 16 R S bytes. Thread-safe. */
GB_API gb_te_result *gb_te_run(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt);
GB_API void gb_te_result_destroy(gb_te_result *res);   /* NULL: no-op */


/* ---- order tracking over a recording (docs/ordertrack.md) ---------------------------- */
typedef enum gb_ordertrack_method {
    GB_ORDERTRACK_COT = 0,   /* computed order tracking in the angle domain (gb_cot_track) */
    GB_ORDERTRACK_VK = 1     /* the Vold-Kalman filter on the time samples (gb_vold_kalman_*) */
} gb_ordertrack_method;

typedef struct gb_ordertrack_options {
    gb_chain_options chain;      /* the tach (any tach_source), channels, span, S. S = 0
                                    (the default here): the smallest power of two >= 64
                                    and >= 4 times the highest order. The run sets
                                    max_speed_variation = INFINITY (any speed law) and,
                                    for COT, keep_angle_signals */
    const double *orders;        /* [n_orders] > 0, distinct, integer or fractional */
    size_t n_orders;             /* 1..64 */
    gb_ordertrack_method method; /* default GB_ORDERTRACK_COT */
    gb_cot_options cot;          /* COT's windows (gb_cot_options_init) */
    gb_vk_options vk;            /* VK's bandwidth and filter order (gb_vk_options_init) */
    double vk_points_hz;         /* VK: the tracks' points per second (every
                                    round(fs / vk_points_hz)-th sample); default 100 */
    int keep_waveforms;          /* VK: keep each order's waveform and amplitude envelope
                                    at every sample of the span */
    int threads;                 /* channels in parallel (OpenMP): 0 = OpenMP's default,
                                    1 = one thread; the result has the same bits whatever
                                    the number */
} gb_ordertrack_options;

GB_API void gb_ordertrack_options_init(gb_ordertrack_options *opt);

typedef struct gb_ordertrack_channel {
    char *name, *unit;           /* unit: the channel's, "" when unknown */
    size_t n_points;             /* COT: analysis windows; VK: points of the tracks */
    double *time_s;              /* [n_points] s on the recording's clock */
    double *rpm;                 /* [n_points] the reference shaft's speed there (COT: at
                                    the window's centre angle, gb_cot_window_times; VK: the
                                    spline's speed at the point) */
    double *amplitude;           /* [n_points * n_orders], point-major: single-sided peak,
                                    in the channel's unit */
    double *phase;               /* [n_points * n_orders] rad, (-pi, pi]: phi of
                                    A cos(k (theta - theta_start) + phi) */
    size_t n_samples;            /* VK with keep_waveforms: the span's samples, else 0 */
    size_t first_sample;         /*   from this sample of the channel (at sample_rate) */
    double sample_rate;          /*   Hz */
    double *waveform;            /* [n_orders * n_samples] order-major, channel's unit */
    double *envelope;            /* [n_orders * n_samples] 2 |x_k|, channel's unit */
} gb_ordertrack_channel;

typedef struct gb_ordertrack_result {
    gb_ordertrack_method method;
    size_t n_orders;
    double *orders;              /* [n_orders] as given */
    size_t revolutions, samples_per_rev;   /* the analysed revolutions, S */
    double theta_start;          /* rad, the reference angle of the phases (stripe 0) */
    double first_edge_s, last_edge_s, mean_rpm, min_rpm, max_rpm;   /* as gb_chain_result, of
                                    the first channel's chain (channels of another length
                                    may analyse other revolutions: each has its own times) */
    size_t n_channels;
    gb_ordertrack_channel *channels;
} gb_ordertrack_result;

/* Amplitude and phase of the orders opt->orders of every selected channel against the
 * speed and time of the reference shaft (docs/ordertrack.md):
 * - the tach and the analysed revolutions as gb_chain_run finds them (any reference
 *   kind, any speed law: max_speed_variation = INFINITY);
 * - COT: the chain's anti-aliased angle-domain signal of each channel
 *   (keep_angle_signals), then gb_cot_track / gb_cot_window_times over its windows;
 * - VK: theta_k(t) = k (theta(t) - theta_start) from the tach's shaft angle at every
 *   sample of each channel between the analysed revolutions' first and last edge, one
 *   plan (gb_vold_kalman_create) for the channels of one rate and length, each channel
 *   filtered (gb_vold_kalman_execute), its tracks read every round(fs / vk_points_hz)
 *   samples.
 * A reference tach (opt->chain.tach) is required (GB_EINVAL).
 * Orders must be > 0, distinct and below S/2 (GB_EINVAL), and lie in the recording's
 * band at the fastest speed: k max_rpm / 60 < 0.45 fs of each channel (GB_EINVAL naming
 * the order, the speed and the limit). Channels run in parallel (opt->threads), each
 * with the same bits as alone. The chain's errors as gb_chain_run's (the channel at
 * fault named). NULL on error. */
GB_API gb_ordertrack_result *gb_ordertrack_run(const gb_recording *rec, const gb_ordertrack_options *opt);
GB_API void gb_ordertrack_result_destroy(gb_ordertrack_result *res);   /* NULL: no-op */

#ifdef __cplusplus
}
#endif
#endif
