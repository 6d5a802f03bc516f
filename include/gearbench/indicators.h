/* gearbench/indicators.h — gear condition indicators of a TSA (docs/indicators.md):
 * the regular, residual and difference signals of one revolution's average and FM0,
 * FM4, NA4, NB4, M6A, M8A, energy ratio, sideband level factor, sideband energy ratio,
 * kurtosis and rms, as the gear-diagnostics literature (Stewart 1977; Zakrajsek,
 * Townsend & Decker 1993; Lebold, McClintic et al. 2000; Decker 2002) and MATLAB's
 * gearConditionMetrics define them. Arrays only (src/dsp): the chain gives the TSA
 * (gearbench/chain.h). Plan/execute: create validates and plans FFTW, execute never
 * allocates. */
#ifndef GEARBENCH_INDICATORS_H
#define GEARBENCH_INDICATORS_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_indicator_options {
    size_t mesh_order;         /* Z: teeth of the gear whose revolutions the TSA spans
                                  (the mesh order), >= 3 so that something is left
                                  between the mesh harmonics and their first sidebands;
                                  Z + 1 <= S/2 */
    int regular_sidebands;     /* 1: the regular signal also holds the first-order
                                  sidebands k Z +- 1 (then the residual is the difference
                                  signal); default 0: mesh harmonics only */
    size_t ser_sidebands;      /* sideband pairs Z +- i, i = 1..n, in the SER; default 6,
                                  capped at Z - 1 and at S/2 - 1 - Z */
    size_t nb4_halfwidth;      /* NB4's band: orders Z - h .. Z + h; 0 (default):
                                  h = (Z - 1) / 2, the widest band that does not reach
                                  half-way to order 0 or 2Z */
} gb_indicator_options;

/* Defaults for a gear of mesh_order teeth. NULL: no-op. */
GB_API void gb_indicator_options_init(gb_indicator_options *opt, size_t mesh_order);

/* One TSA's indicators (NAN where the formula's denominator is zero: a signal with
 * nothing in it, see docs/indicators.md "When an indicator is not defined"). */
typedef struct gb_indicator_values {
    double fm0;                   /* peak-to-peak TSA / sum of mesh-harmonic amplitudes */
    double fm4;                   /* normalised 4th moment (kurtosis) of the difference signal */
    double m6a, m8a;              /* normalised 6th and 8th moments of the difference signal */
    double na4;                   /* 4th moment of the residual over the run's mean variance */
    double nb4;                   /* the same of the envelope of the mesh band */
    double energy_ratio;          /* rms(difference) / rms(regular, mesh harmonics only) */
    double sideband_level_factor; /* (A[Z-1] + A[Z+1]) / standard deviation of the TSA */
    double ser;                   /* sum_i (A[Z-i] + A[Z+i]) / A[Z], i = 1..ser_sidebands */
    double kurtosis;              /* of the TSA */
    double rms;                   /* of the TSA (its mean included) */
    double crest_factor;          /* max |TSA| / rms */
    double peak_to_peak;          /* max - min of the TSA */
    double rms_residual, rms_difference;
    size_t run_length;            /* M: TSAs in the NA4/NB4 run, this one included */
    size_t mesh_harmonics;        /* k Z <= S/2 counted in the regular signal and FM0 */
    size_t ser_sidebands;         /* pairs used in the SER */
    size_t nb4_halfwidth;         /* h used */
} gb_indicator_values;

/* Where the signals are written ([S] each, any may be NULL). */
typedef struct gb_indicator_signals {
    double *regular, *residual, *difference, *envelope;
} gb_indicator_signals;

typedef struct gb_indicators gb_indicators;

/* Plan for TSAs of S samples per revolution (even, in [8, 2^24]) and opt (GB_EINVAL:
 * mesh_order < 3 or Z + 1 > S/2, naming what to give instead). FFTW_ESTIMATE plans
 * (planning serialised inside the library): the same input gives the same bits. NULL on
 * error. */
GB_API gb_indicators *gb_indicators_create(size_t samples_per_rev, const gb_indicator_options *opt);
/* The indicators of tsa[S], and the signals when sig (and its members) are not NULL.
 * NA4 and NB4 divide by the mean variance of the residual (the envelope) over the run
 * of TSAs executed since create or the last reset, this one included, so that a run
 * of TSAs over a test shows a growing fault against the earlier state; a single TSA
 * (run_length 1) gives the normalised kurtosis of its own residual (envelope).
 * GB_EDATA on NaN/Inf in tsa (the run is left as it was). Never allocates; one thread
 * at a time per object. */
GB_API int gb_indicators_execute(gb_indicators *ind, const double *tsa, gb_indicator_values *out,
                                 const gb_indicator_signals *sig);
/* Start a new NA4/NB4 run. */
GB_API void gb_indicators_reset(gb_indicators *ind);
GB_API void gb_indicators_destroy(gb_indicators *ind);   /* NULL: no-op */

#ifdef __cplusplus
}
#endif
#endif
