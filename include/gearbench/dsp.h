/* gearbench/dsp.h — the angle domain and what follows it (SPEC 3.4-3.7, 3.9-3.11):
 * anti-aliased resampling of a channel at uniform shaft angles, the time synchronous
 * average, the order spectrum, the mesh-order index, normalisation, and the check-1 /
 * check-2 comparisons; and gb_chain, which runs the whole measurement chain on a
 * recording the same way for bench and model data.
 * Processors follow plan/execute: create validates and allocates (and plans FFTW),
 * execute never allocates and may run concurrently on different objects. */
#ifndef GEARBENCH_DSP_H
#define GEARBENCH_DSP_H

#include <stddef.h>

#include "gearbench/recording.h"
#include "gearbench/tach.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- angle-domain resampler ------------------------------------------------------ */
typedef struct gb_resampler gb_resampler;

/* Plan the resampling of signals of n_in samples at fs (from t = 0) at the times
 * t_query[n_out] (ascending, within the record; usually from gb_tach_angle_grid).
 * cutoff_hz > 0 low-passes the signal first (linear-phase FIR, zero delay) so that no
 * order above S/2 aliases at the lowest instantaneous speed; <= 0 or >= fs/2: none.
 * The interpolation is band-limited (order amplitudes within 0.1 % up to 0.8 of
 * Nyquist). t_query is copied. */
gb_resampler *gb_resampler_create(double fs, size_t n_in, const double *t_query, size_t n_out,
                                  double cutoff_hz);
/* y[n_out] from x[n_in]; GB_EDATA on NaN/Inf in x. Never allocates. */
int gb_resampler_execute(gb_resampler *rs, const double *x, double *y);
void gb_resampler_destroy(gb_resampler *rs);

/* The anti-alias cut-off for S samples per revolution at the lowest speed seen
 * (rev/s): 0.45 * S * min_rev_per_s, i.e. a margin below S/2 orders. */
double gb_resampler_cutoff(size_t samples_per_rev, double min_rev_per_s);

/* ---- TSA and orders ----------------------------------------------------------------- */
/* tsa[S] = mean over revolutions of y[r*S + j]. */
int gb_tsa_compute(const double *y, size_t revolutions, size_t samples_per_rev, double *tsa);

typedef struct gb_orders gb_orders;
/* FFTW r2c plan for S-sample TSAs (S even, >= 4); FFTW_ESTIMATE, so results are
 * reproducible bit for bit. Create from one thread at a time. */
gb_orders *gb_orders_create(size_t samples_per_rev);
/* amplitude[S/2]: single-sided peak amplitudes, amplitude[0] = mean, amplitude[k] = A
 * for A cos(k theta + phi). phase[S/2] (rad, may be NULL). */
int gb_orders_execute(gb_orders *o, const double *tsa, double *amplitude, double *phase);
void gb_orders_destroy(gb_orders *o);

/* ---- normalisation and comparisons ------------------------------------------------ */
/* out[i] = x[i] / max_i |x[i]|; GB_EDATA when all are zero or any is not finite. */
int gb_normalize_max(const double *x, size_t n, double *out);

/* Check 1: shape of two TSAs of one length. Each is made zero-mean and scaled to unit
 * peak; the circular shift of `num` maximising their cross-correlation aligns them. */
typedef struct gb_shape_metrics {
    double correlation;   /* Pearson coefficient after alignment, [-1, 1] */
    double nrmse;         /* rms(exp_n - num_n) / (max(exp_n) - min(exp_n)) after alignment */
    double shift_deg;     /* shift applied to num, (-180, 180] degrees of the reference shaft */
    size_t shift_samples;
} gb_shape_metrics;
/* aligned_num[n] (may be NULL) receives num normalised and shifted. */
int gb_shape_compare(const double *exp, const double *num, size_t n, gb_shape_metrics *m,
                     double *aligned_num);

/* Check 2: two series of indices (over speed or torque), each normalised by its max. */
typedef struct gb_trend_metrics {
    double agreement;        /* fraction of successive changes with the same sign, [0, 1] */
    double max_difference;   /* max |exp_n - num_n| */
    int exp_rising, num_rising; /* 1 if the series rises monotonically */
} gb_trend_metrics;
int gb_trend_compare(const double *exp, const double *num, size_t n, gb_trend_metrics *m);

/* ---- the measurement chain on a recording -------------------------------------------- */
typedef struct gb_chain_options {
    const char *tach;            /* reference tach channel name */
    gb_tach_options tach_opt;    /* ppr etc.; ppr 0 = take the channel's ppr attribute */
    size_t samples_per_rev;      /* S, even, default 1024 */
    size_t mesh_order;           /* index order: Z_w for worm revolutions; default 1 */
    const char *const *channels; /* channels to process, NULL = all but pulse channels */
    size_t n_channels;
    int keep_angle_signals;      /* keep the resampled signals in the result */
} gb_chain_options;

void gb_chain_options_init(gb_chain_options *opt);

typedef struct gb_chain_channel {
    char *name;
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
    double *t_query;            /* [revolutions * S] s */
    size_t n_channels;
    gb_chain_channel *channels; /* [n_channels] */
} gb_chain_result;

/* IAS, angle grid, anti-aliased resampling, TSA, orders and index for every selected
 * channel against the reference tach. Channels at another sample rate than the tach
 * are resampled on their own time base. NULL on error. */
gb_chain_result *gb_chain_run(const gb_recording *rec, const gb_chain_options *opt);
void gb_chain_result_destroy(gb_chain_result *res);

#ifdef __cplusplus
}
#endif
#endif
