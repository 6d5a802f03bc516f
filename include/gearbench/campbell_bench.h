/* gearbench/campbell_bench.h — the Campbell diagram over a bench run-up (docs/campbell.md
 * "The bench map underneath"): the rpm-frequency map (waterfall) of the chosen channels
 * of a recording (gb_ordermap_run with `frequency`, gearbench/ordermap_run.h) drawn
 * under the model's diagram (gb_campbell_compute, gearbench/model.h), sharing its axes,
 * and, for each crossing of an order line with a mode, the bench map's largest amplitude
 * along that order line near the crossing speed: the bench's resonance speed beside the
 * model's. The reference tach is taken as the worm shaft (the diagram's speed axis). */
#ifndef GEARBENCH_CAMPBELL_BENCH_H
#define GEARBENCH_CAMPBELL_BENCH_H

#include "gearbench/api.h"

#include <jansson.h>
#include <stddef.h>

#include "gearbench/model.h"
#include "gearbench/ordermap_run.h"
#include "gearbench/recording.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_campbell_bench_options {
    gb_ordermap_run_options map;  /* the bench map (frequency is set by the run) */
    double min_sweep;             /* refuse a recording whose speed spans less than this
                                     fraction of its mean over the analysed revolutions,
                                     or fewer than 3 speed bins; default 0.05 */
    double peak_window;           /* the search either side of a crossing speed r_c:
                                     [r_c (1 - w), r_c (1 + w)], (0, 1); default 0.15 */
} gb_campbell_bench_options;

GB_API void gb_campbell_bench_options_init(gb_campbell_bench_options *opt);

#define GB_CAMPBELL_MIN_PROMINENCE_DB 3.0

typedef struct gb_campbell_bench_peak {
    size_t crossing;        /* index into the diagram's crossings */
    size_t channel;         /* index into map->channels */
    int found;              /* 0: no map bin in the window (the rest is NAN) */
    int local_maximum;      /* 1: the largest value lies inside the window, not on its
                               edge (an edge value is a slope, not a resonance), and
                               stands at least GB_CAMPBELL_MIN_PROMINENCE_DB above the
                               larger of the window's two end values */
    double rpm;             /* centre of the speed bin of the largest amplitude along the
                               order line f = k rpm / 60 in the window */
    double frequency_hz;    /* k rpm / 60 there */
    double amplitude;       /* the map's peak amplitude along the line there, in the
                               channel's unit: sqrt(the power of the lines within 3 of f
                               / 1.5, the Hann window's noise bandwidth in lines), which
                               reads a sine's amplitude wherever f falls between lines */
    double prominence_db;   /* 20 log10(amplitude / the larger window end value) */
    double rpm_lo, rpm_hi;  /* the window searched (clipped to the map's bins) */
} gb_campbell_bench_peak;

typedef struct gb_campbell_bench {
    gb_ordermap_result *map;      /* owned: the rpm-frequency map */
    char *source;                 /* the recording's path */
    char *tach;                   /* the reference channel */
    double peak_window;
    size_t n_peaks;               /* n_crossings n_channels, crossing-major */
    gb_campbell_bench_peak *peaks;
    int map_borrowed;             /* 1: map belongs to the caller (a validation's run-up
                                     test, docs/validate.md "Check 3"), not freed here */
} gb_campbell_bench;

/* The bench map of the recording at path (only the tach and the chosen channels read;
 * opt->map.chain as for gb_ordermap_run_file, tach name required). GB_EDATA when the
 * speed does not sweep (opt->min_sweep: the message gives the speeds found), the map's
 * and the chain's errors. NULL on error. */
GB_API gb_campbell_bench *gb_campbell_bench_run(const char *path, const gb_read_options *ropt,
                                                const gb_campbell_bench_options *opt);
/* The map's speed range: its first and last bin centres (rpm). */
GB_API void gb_campbell_bench_range(const gb_campbell_bench *b, double *rpm_lo, double *rpm_hi);
/* The bench peak of each crossing of c on each channel (replacing any earlier ones).
 * GB_EINVAL for NULL, GB_ENOMEM. */
GB_API int gb_campbell_bench_peaks(gb_campbell_bench *b, const gb_campbell *c);
GB_API void gb_campbell_bench_destroy(gb_campbell_bench *b);   /* NULL: no-op */

/* gb_campbell_json's document plus "bench": {"source", "tach", "kind": "frequency",
 * "channels": [{"name", "unit"}], "rpm": [bin centres], "rpm_step", "resolution_hz",
 * "sample_rate_hz", "frames", "min_rpm", "max_rpm", "peak_window"}, and in each crossing
 * "bench": [{"channel", "found", "local_maximum", "prominence_db", "rpm", "frequency_hz", "amplitude",
 * "unit", "rpm_difference" (bench - model), "window_rpm": [lo, hi]}] (one per channel).
 * New reference; NULL on GB_ENOMEM. */
GB_API json_t *gb_campbell_bench_json(const gb_campbell *c, const gb_campbell_bench *b);
/* Write by extension, atomically: .json (the document above), .csv (comment lines
 * naming the map's source, then order,harmonic,mode,dof,rpm,frequency_hz,damping_ratio,
 * torque_Nm,channel,bench_found,bench_local_maximum,bench_rpm,bench_frequency_hz,
 * bench_amplitude,bench_prominence_db: one row per crossing and channel), .html (per channel the diagram
 * over the map drawn as a colour image, PNG as a data URI, with its colour bar; the
 * crossings' table with the bench's speeds). GB_EINVAL for another extension,
 * GB_ECANTCREAT / GB_EIO / GB_ENOMEM. tool_version NULL: "gearbench VERSION". */
GB_API int gb_campbell_bench_write(const gb_campbell *c, const gb_campbell_bench *b, const char *path,
                                   const char *tool_version);

#ifdef __cplusplus
}
#endif
#endif
