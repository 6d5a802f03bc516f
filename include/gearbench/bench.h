/* gearbench/bench.h — the numerical bench (docs/model.md, docs/design.md): the LP model
 * of model.h integrated (its state handed over at every output time) and acquired as a
 * bench would record it: sampling, band-limited tach pulse trains, the run's metadata,
 * into a recording (recording.h) whole or a block at a time. The synthetic bench built on
 * it is synth.h. */
#ifndef GEARBENCH_BENCH_H
#define GEARBENCH_BENCH_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/model.h"
#include "gearbench/progress.h"
#include "gearbench/recording.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the numerical bench (docs/model.md) ----------------------------------------------- */

/* Called at every recorded sample (after settling), t counted from the start of the
 * simulation. Return non-zero to stop (the simulation then fails with GB_ECANCELLED). */
typedef int (*gb_sim_observer)(const gb_model_state *s, void *user);

/* Simulate from the statics for settle_s + duration_s and record, at sample_rate_Hz
 * after settle_s, the channels bearing_worm_x|y|z, bearing_gear_x|y|z (N), theta_worm,
 * theta_gear (rad, total), te (m, delta), mesh_force (N), torque_worm (N m) and the
 * band-limited pulse trains tach_worm, tach_gear (V, ppr attributes), with /meta
 * (speed_rpm, torque_Nm, integrator, mu, alpha_per_s, beta_s, duration_s, settle_s,
 * lead_angle_deg, description). *out is a new recording (caller destroys). progress
 * may be NULL. rk4 refuses an unstable step (GB_EUNSTABLE). */
GB_API int gb_simulate(const gb_params *p, gb_recording **out, gb_progress_fn progress, void *user);

/* The same with an observer called at every recorded sample; out may be NULL to
 * skip building the recording; fn may be NULL. */
GB_API int gb_simulate_observe(const gb_params *p, gb_sim_observer fn, void *fn_user,
                        gb_recording **out, gb_progress_fn progress, void *user);

/* The recording delivered a block at a time as it is integrated (written as it comes,
 * never held whole): begin receives the channels gb_simulate's recording has, in its
 * order (the tach channels last, with their ppr); block receives samples [first, first +
 * n) of every channel, x[c][0, n), in order, n = block_samples except the last (0:
 * 8192). The samples are gb_simulate's to the bit (the pulse trains through
 * gb_pulse_stream). Holds a few blocks. A non-zero return of begin or block stops the
 * simulation with the error the callback set (gb_error_set), else GB_ECANCELLED "cancelled". */
typedef struct gb_sim_layout {
    size_t n_channels;
    const char *const *names;     /* [n_channels] */
    const char *const *units;     /* [n_channels] */
    const int *ppr;               /* [n_channels], 0: none */
    double sample_rate;           /* Hz */
    size_t length;                /* samples per channel */
} gb_sim_layout;

typedef struct gb_sim_sink {
    int (*begin)(const gb_sim_layout *layout, void *user);
    int (*block)(size_t first, size_t n, const double *const *x, void *user);
    void *user;
    size_t block_samples;
} gb_sim_sink;

/* *meta (may be NULL) receives a recording holding gb_simulate's /meta only (known at
 * the end: the solver's step counts). */
GB_API int gb_simulate_sink(const gb_params *p, const gb_sim_sink *sink, gb_recording **meta,
                     gb_progress_fn progress, void *user);

#ifdef __cplusplus
}
#endif
#endif
