/* gearbench/ordermap_run.h — order maps over a recording (docs/orders.md): the tach and
 * the channels resampled at uniform shaft angles by the chain (gearbench/chain.h, with
 * no speed limit: the anti-aliasing is in orders, valid over any speed law), then one
 * rpm-order map per channel (gearbench/ordermap.h); or, with `frequency`, the
 * rpm-frequency map (waterfall) of each channel's time signal, each frame placed at the
 * shaft speed at its centre. Channels are mapped in parallel (OpenMP), with the same
 * bits as on one thread. */
#ifndef GEARBENCH_ORDERMAP_RUN_H
#define GEARBENCH_ORDERMAP_RUN_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/chain.h"
#include "gearbench/ordermap.h"
#include "gearbench/recording.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_ordermap_run_options {
    gb_chain_options chain;     /* the reference (tach, tach_source, tach_opt, counts_per_rev),
                                   the channels, from_s/to_s as for gb_chain_run;
                                   samples_per_rev 0 (the default here): the smallest power
                                   of two above 2 (orders_max + 1); max_speed_variation,
                                   keep_angle_signals and drop_time_grid are set by the run */
    double orders_max;          /* > 0, below S/2; default 50 */
    double resolution;          /* order resolution 1/W, W = round(1 / resolution) whole
                                   revolutions per frame (1/resolution must be whole within
                                   1e-9: GB_EINVAL); default 0.25 */
    double overlap;             /* [0, 0.95], default 0.5 */
    double rpm_step;            /* speed bin width, rpm; 0: automatic (gb_ordermap_options) */
    int frequency;              /* 1: the rpm-frequency map instead */
    double resolution_hz;       /* frequency map: fs / N, N even (rounded up to even);
                                   default 0: N = 4096 at every rate */
    double max_frequency_hz;    /* frequency map: the axis' top, <= 0: fs / 2 */
    int threads;                /* channels mapped at once; 0: OpenMP's default */
} gb_ordermap_run_options;

GB_API void gb_ordermap_run_options_init(gb_ordermap_run_options *opt);

typedef struct gb_ordermap_channel {
    char *name, *unit;          /* unit "" when unknown */
    double *amplitude;          /* [n_rpm n_axis] single-sided peak, power averaged per bin */
} gb_ordermap_channel;

typedef struct gb_ordermap_result {
    int frequency;              /* 0: axis in orders, 1: in Hz */
    size_t n_rpm;               /* non-empty speed bins */
    double *rpm;                /* [n_rpm] bin centres, ascending */
    size_t *frames_per_bin;     /* [n_rpm] */
    double rpm_step;
    size_t n_axis;
    double *axis;               /* [n_axis] orders (j / W) or Hz (j fs / N) */
    size_t n_frames;
    double *frame_rpm;          /* [n_frames] each frame's speed */
    double *frame_time_s;       /* [n_frames] each frame's centre, s on the recording's clock */
    size_t frame_len, hop;      /* samples (angle samples for an order map) */
    size_t samples_per_rev, window_revs, revolutions;   /* order map (0 for frequency) */
    double fs;                  /* frequency map: the channels' rate (0 for orders) */
    double overlap;
    double first_edge_s, last_edge_s;   /* the analysed revolutions (chain) */
    double min_rpm, max_rpm, mean_rpm;  /* over them */
    gb_tach *tach;              /* owned: the reference as the chain built it */
    size_t n_channels;
    gb_ordermap_channel *channels;
} gb_ordermap_result;

/* The maps of every selected channel. Order map: gb_chain_run (keep_angle_signals, the
 * grid's times, max_speed_variation INFINITY) over the whole revolutions, then
 * gb_ordermap_create on the grid's times and gb_ordermap_execute per channel.
 * Frequency map: the chain's tach and analysed revolutions; frames of each channel's
 * samples that lie within them, each at gb_shaft_angle_speed at its centre; every
 * channel at one rate (GB_EINVAL otherwise). Errors (NULL): gb_chain_run's, the maps'
 * (GB_EDATA with fewer revolutions than one frame), GB_EINVAL for bad options. */
GB_API gb_ordermap_result *gb_ordermap_run(const gb_recording *rec, const gb_ordermap_run_options *opt);
/* The same from a file (order map: gb_chain_run_file, reading only what the chain needs;
 * frequency map: the tach and the selected channels read whole). Same bits, same errors. */
GB_API gb_ordermap_result *gb_ordermap_run_file(const char *path, const gb_read_options *ropt,
                                                const gb_ordermap_run_options *opt);
GB_API void gb_ordermap_result_destroy(gb_ordermap_result *res);   /* NULL: no-op */

#ifdef __cplusplus
}
#endif
#endif
