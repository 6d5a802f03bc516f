/* gearbench/insights.h — studying the model (paper section 5.3, Table 8, Figs. 24-29,
 * Table 9; README.md): the force contributions of the equation of motion per body
 * and direction (meshing K q, viscous alpha M qdot + beta K qdot, friction K_f q = mu N t),
 * their means and mesh harmonics computed through the same measurement chain as the
 * validation's Index_TSA, and parameter sweeps over a grid or a sampled design
 * (OpenMP, shardable across machines, mergeable) with the percentile bands and Sobol'
 * indices of a sampled one (docs/uncertainty.md); their JSON, CSV and HTML page of plots
 * are written by the report layer (gearbench/results.h).
 *
 * Sign convention: a contribution is the generalised force as it stands on the
 * left-hand side of M q'' + C q' + K q + f_f = f_e (gb_model_state's mesh[], viscous[],
 * friction[]), i.e. the force the body applies to the mesh / damper / sliding contact,
 * the same sense as the bearing forces (force of the body on its bearing). On average
 * over whole revolutions mesh + viscous + friction = -bearing for every translation.
 * Units: N for forces, m for the TE, W for powers, rpm for speeds.
 *
 * Thread safety: everything here may run on distinct objects from distinct threads
 * (FFTW planning is serialised inside the library); gb_sweep_run runs its points in
 * parallel itself. */
#ifndef GEARBENCH_INSIGHTS_H
#define GEARBENCH_INSIGHTS_H

#include "gearbench/api.h"
#include "gearbench/chain.h"
#include "gearbench/distribute.h"

#include <stddef.h>
#include <jansson.h>

#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/progress.h"
#include "gearbench/recording.h"
#include "gearbench/sample.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- force contributions (paper Table 8, Figs. 24-27) -------------------------------- */

#define GB_CONTRIB_BODIES 2     /* worm, gear */
#define GB_CONTRIB_DIRS 3       /* x, y, z */
#define GB_CONTRIB_KINDS 3      /* mesh, viscous, friction */
#define GB_CONTRIB_HARMONICS 3  /* orders Z_w, 2 Z_w, 3 Z_w of the worm revolution */

enum { GB_BODY_WORM = 0, GB_BODY_GEAR = 1 };
enum { GB_DIR_X = 0, GB_DIR_Y = 1, GB_DIR_Z = 2 };
enum { GB_CONTRIB_MESH = 0, GB_CONTRIB_VISCOUS = 1, GB_CONTRIB_FRICTION = 2 };

/* "worm"/"gear", "x"/"y"/"z", "mesh"/"viscous"/"friction"; NULL out of range. */
GB_API const char *gb_contrib_body_name(int body);
GB_API const char *gb_contrib_dir_name(int dir);
GB_API const char *gb_contrib_kind_name(int kind);
/* The series channel of one contribution, "<kind>_<body>_<dir>" ("friction_worm_x"),
 * into buf[n]. GB_EINVAL out of range or when buf is too small. */
GB_API int gb_contrib_channel_name(int body, int dir, int kind, char *buf, size_t n);
/* The bearing force of a body in a direction, "bearing_<body>_<dir>" ("bearing_worm_x"):
 * the model's recording channel and its key in sweep.json, into buf[n]. GB_EINVAL out
 * of range or when buf is too small. */
GB_API int gb_contrib_bearing_name(int body, int dir, char *buf, size_t n);

/* One contribution in one direction of one body. */
typedef struct gb_contrib_value {
    double mean;                            /* N, orders[0] of the TSA (paper Fig. 26) */
    double harmonic[GB_CONTRIB_HARMONICS];  /* N, amplitudes at orders Z_w, 2 Z_w, 3 Z_w */
    double harmonics;                       /* N, their sum (paper Fig. 27) */
} gb_contrib_value;

/* Everything one operating point gives: the contributions and what a sweep reports. */
typedef struct gb_contributions {
    gb_contrib_value value[GB_CONTRIB_BODIES][GB_CONTRIB_DIRS][GB_CONTRIB_KINDS];
    double bearing_mean[GB_CONTRIB_BODIES][GB_CONTRIB_DIRS];  /* N, bearing_<body>_<dir> */
    double bearing_index[GB_CONTRIB_BODIES][GB_CONTRIB_DIRS]; /* N, its Index_TSA */
    double te_index;          /* m, Index_TSA of te (delta) */
    double mean_rpm;          /* worm speed over the analysed revolutions (tach_worm) */
    double power_in_W;        /* mean input power: shaft torque x motor speed */
    double power_out_W;       /* mean output power: load torque x gear speed */
    double efficiency;        /* power_out_W / power_in_W; NAN when power_in_W <= 0 */
    size_t revolutions;       /* whole worm revolutions averaged */
    size_t samples_per_rev;   /* S */
    size_t mesh_order;        /* Z_w: the index order of a TSA over worm revolutions */
} gb_contributions;

typedef struct gb_contrib_options {
    size_t samples_per_rev;   /* S, even, default 1024; 3 Z_w < S/2 */
    size_t mesh_order;        /* 0 (default): Z_w from the recording's meta worm_starts */
} gb_contrib_options;

GB_API void gb_contrib_options_init(gb_contrib_options *opt);

/* Simulate p (gb_simulate_observe) and return the numerical bench recording
 * (docs/model.md) with, in addition, one channel per contribution (18: kind x body x
 * direction, named by gb_contrib_channel_name, N) and power_in, power_out (W), all at
 * the output sample rate. *series is new (caller destroys). Errors of gb_simulate;
 * GB_EDATA when the worm does not turn (no tach to average over). */
GB_API int gb_contributions_simulate(const gb_params *p, gb_recording **series,
                              gb_progress_fn progress, void *user);

/* The measurement chain (gb_chain_run: tach_worm, TSA over worm revolutions, orders)
 * on such a recording: means (orders[0]) and the first three mesh harmonics of every
 * contribution, Index_TSA (order Z_w) and mean of each bearing force, Index_TSA of te,
 * mean powers and the efficiency. Missing channels: GB_ENOTFOUND; chain errors as
 * gb_chain_run. opt may be NULL (defaults). Not concurrent with FFTW planning. */
GB_API int gb_contributions_analyse(const gb_recording *series, const gb_contrib_options *opt,
                             gb_contributions *out);

/* Both: simulate and analyse. series (may be NULL) receives the recording. */
GB_API int gb_contributions_compute(const gb_params *p, const gb_contrib_options *opt,
                             gb_contributions *out, gb_recording **series,
                             gb_progress_fn progress, void *user);


/* ---- parameter sweeps (paper Table 9, Figs. 28-29) ----------------------------------- */

/* A grid: base parameters and up to GB_SWEEP_MAX_AXES axes, each a parameter key with
 * a list of values (strings in file units, applied with gb_params_set). The points are
 * the Cartesian product in row-major order: the last axis varies fastest, i.e. point
 * k has index i_a = (k / stride_a) mod n_a with stride_a the product of the lengths of
 * the axes after a (as nested loops in the order the axes were added). */
#define GB_SWEEP_MAX_AXES 8
#define GB_SWEEP_MAX_POINTS 1000000

typedef struct gb_sweep gb_sweep;

/* A grid over `base` (copied) with no axes (one point: the base). NULL on ENOMEM. */
GB_API gb_sweep *gb_sweep_create(const gb_params *base);
GB_API void gb_sweep_destroy(gb_sweep *s);

/* Add an axis from "section.key=v1,v2,..." (spaces around items allowed). Every value
 * is checked now, on a copy of the base, by gb_params_set and gb_params_validate:
 * GB_ECONFIG naming the key for an unknown key, a malformed value or one out of range
 * (e.g. friction.mu=-1); GB_EINVAL for an empty list or item, a value listed twice, a
 * key varied twice, more than GB_SWEEP_MAX_AXES axes or GB_SWEEP_MAX_POINTS points. */
GB_API int gb_sweep_add_axis(gb_sweep *s, const char *spec);
/* The same with the key and the values given separately (copied). */
GB_API int gb_sweep_add_axis_values(gb_sweep *s, const char *key, const char *const *values,
                             size_t n);

GB_API const gb_params *gb_sweep_base(const gb_sweep *s);
GB_API size_t gb_sweep_axis_count(const gb_sweep *s);
GB_API const char *gb_sweep_axis_key(const gb_sweep *s, size_t axis);          /* NULL beyond */
GB_API size_t gb_sweep_axis_length(const gb_sweep *s, size_t axis);            /* 0 beyond */
GB_API const char *gb_sweep_axis_value(const gb_sweep *s, size_t axis, size_t i); /* NULL beyond */
/* Number of points: the product of the axis lengths (1 without axes). */
GB_API size_t gb_sweep_point_count(const gb_sweep *s);
/* idx[axis_count] for point k (GB_EINVAL for k out of range). */
GB_API int gb_sweep_point_indices(const gb_sweep *s, size_t k, size_t *idx);
/* The base with point k's values applied (GB_EINVAL for k out of range, then the
 * errors of gb_params_set). */
GB_API int gb_sweep_point_params(const gb_sweep *s, size_t k, gb_params *out);

/* Shards for a cluster's job array: point k (0-based) belongs to shard
 * (k mod n_shards) + 1, shards numbered 1..n_shards. 1 when it does, 0 when not or for
 * a bad shard (shard == 0, shard > n_shards). */
GB_API int gb_sweep_shard_contains(size_t k, size_t shard, size_t n_shards);

/* ---- sampled designs: uncertainty propagation (docs/uncertainty.md) ----------------- */

/* Instead of a grid, a sweep can run a sampled design over `factors`: parameter keys
 * with a distribution each (gearbench/sample.h). Its points are rows of the design; the
 * machinery of grids (parallel points, shards, checkpoints, resume, merge) is the same.
 * A sampled sweep has no axes and a grid has no factors. */
typedef enum gb_sweep_design {
    GB_SWEEP_GRID = 0,      /* the Cartesian grid of the axes */
    GB_SWEEP_LHS = 1,       /* n Latin hypercube points (gb_lhs): percentile bands */
    GB_SWEEP_SALTELLI = 2   /* Saltelli's design of n base samples (gb_saltelli_design):
                               n (d + 2) points, bands and Sobol' indices */
} gb_sweep_design;
#define GB_SWEEP_MAX_FACTORS 32
#define GB_SWEEP_MIN_SAMPLES 4

/* A sampled design over `base` (copied) without factors yet: `n` samples (LHS points,
 * or Saltelli's base samples), drawn from `seed`. NULL with GB_EINVAL for a design
 * that is not LHS or Saltelli, n < GB_SWEEP_MIN_SAMPLES ("a variance and 5/95 % bands
 * need more points"), n > GB_SWEEP_MAX_POINTS or a seed above INT64_MAX (sweep.json
 * keeps it as a JSON integer); NULL on ENOMEM. */
GB_API gb_sweep *gb_sweep_create_sampled(const gb_params *base, gb_sweep_design design, size_t n,
                                         uint64_t seed);
/* Add a factor from "section.key=normal:MEAN:SD" or "section.key=uniform:LO:HI". The
 * design is drawn again over every factor (each factor is one dimension, in the order
 * added). GB_EINVAL naming the problem for: a grid sweep, a malformed spec (the errors
 * of gb_dist_parse), a key varied twice, more than GB_SWEEP_MAX_FACTORS factors, more
 * than GB_SWEEP_MAX_POINTS points, a key without a numeric range (a choice or a path)
 * or one whose values must be integers, a distribution whose support
 * (gb_dist_support: a normal's MEAN +- 6 SD) leaves the key's physical range
 * (gb_params_range) or a value the base refuses (gb_params_validate); GB_ECONFIG for an
 * unknown key. */
GB_API int gb_sweep_add_factor(gb_sweep *s, const char *spec);
GB_API int gb_sweep_add_factor_dist(gb_sweep *s, const char *key, const gb_dist *d);

GB_API gb_sweep_design gb_sweep_design_kind(const gb_sweep *s);
GB_API size_t gb_sweep_samples(const gb_sweep *s);     /* n; 0 for a grid */
GB_API uint64_t gb_sweep_seed(const gb_sweep *s);      /* 0 for a grid */
GB_API size_t gb_sweep_factor_count(const gb_sweep *s);
GB_API const char *gb_sweep_factor_key(const gb_sweep *s, size_t j);         /* NULL beyond */
GB_API const gb_dist *gb_sweep_factor_dist(const gb_sweep *s, size_t j);     /* NULL beyond */
/* The value of factor j at point k (file units), NAN beyond. */
GB_API double gb_sweep_point_value(const gb_sweep *s, size_t k, size_t j);

/* What a point varies, for grids and designs alike: the axes of a grid, the factors of a
 * design. */
GB_API size_t gb_sweep_param_count(const gb_sweep *s);
GB_API const char *gb_sweep_param_key(const gb_sweep *s, size_t j);          /* NULL beyond */
/* Parameter j's value at point k as text into buf[n]: the axis value as given, or the
 * factor's value as %.17g. GB_EINVAL out of range or for a buf too small. */
GB_API int gb_sweep_point_value_text(const gb_sweep *s, size_t k, size_t j, char *buf, size_t n);

typedef struct gb_sweep_result gb_sweep_result;

typedef struct gb_sweep_options {
    gb_contrib_options analysis;
    int jobs;                 /* threads (OpenMP), >= 1; 0 = one per core */
    size_t shard, shards;     /* run shard `shard` of `shards` (1-based); 1 of 1 = all */
    /* Resuming: the points of this result (a checkpoint, or a finished sweep.json) are
     * taken as they are, not run again; its grid, analysis and shard must be this run's
     * (GB_EDATA naming the first setting that differs). NULL: run every point. */
    const gb_sweep_result *resume;
    /* Called after each point that ran, one thread at a time, with the points done so
     * far (the resumed ones included, ascending; valid during the call): write it as a
     * checkpoint (gb_sweep_write_json). A non-zero return stops the run with the error
     * it set (GB_EIO: a checkpoint that cannot be written). NULL: none. */
    int (*checkpoint)(const gb_sweep_result *done, void *user);
    void *checkpoint_user;
    size_t stop_after;        /* > 0: stop (GB_EINVAL) once that many points ran (a test's
                                 stand-in for a kill); 0: no limit */
    /* The ranks the points are spread over (gearbench/distribute.h, docs/mpi.md); NULL:
     * the serial one. With more than one rank every rank calls gb_sweep_run with the same
     * grid and options; the points to run go out in rounds of size x jobs, each round
     * gathered to every rank, then checkpoint and progress are called on the ranks that
     * set them (rank 0) and the ranks agree to go on. Only rank 0 needs resume: its
     * points and have-list reach the others. Every rank returns the whole result. */
    const gb_distributor *distributor;
} gb_sweep_options;

GB_API void gb_sweep_options_init(gb_sweep_options *opt);

typedef struct gb_sweep_point {
    size_t index;             /* k in the whole grid */
    int status;               /* GB_OK, or the error that stopped this point */
    char message[256];        /* its message ("" when ok) */
    gb_contributions result;  /* valid when status == GB_OK */
} gb_sweep_point;

/* Run the points of the shard (all of them for 1 of 1): each point simulated on its
 * own thread (gb_contributions_simulate), the analyses serialised. The outcome does
 * not depend on jobs: every point is computed the same way, bit for bit. A point that
 * fails is recorded with its status and message and the others go on; the run itself
 * fails (NULL *out) only for bad options (GB_EINVAL: shard 0 or > shards, jobs < 0),
 * out of memory or cancellation through progress (called from one thread at a time
 * with the fraction of points done). */
GB_API int gb_sweep_run(const gb_sweep *s, const gb_sweep_options *opt, gb_sweep_result **out,
                 gb_progress_fn progress, void *user);
GB_API void gb_sweep_result_destroy(gb_sweep_result *r);

/* The grid the result belongs to (owned by the result). */
GB_API const gb_sweep *gb_sweep_result_grid(const gb_sweep_result *r);
/* The shard it holds: 1 of 1 for a whole grid (also a merged one). */
GB_API void gb_sweep_result_shard(const gb_sweep_result *r, size_t *shard, size_t *shards);
/* The analysis options its points were computed with (owned by the result; NULL for a
 * NULL result). */
GB_API const gb_contrib_options *gb_sweep_result_analysis(const gb_sweep_result *r);
/* Points held, ascending in index; i < gb_sweep_result_count. */
GB_API size_t gb_sweep_result_count(const gb_sweep_result *r);
GB_API const gb_sweep_point *gb_sweep_result_point(const gb_sweep_result *r, size_t i);
/* GB_OK when every point succeeded, else the status of the first failed point (its
 * message recorded with gb_error_set, prefixed with the point's values). */
GB_API int gb_sweep_result_status(const gb_sweep_result *r);

/* Back from sweep.json, the document gb_sweep_result_json (gearbench/results.h) writes
 * (numbers round-trip exactly). GB_EDATA naming what is wrong
 * for anything malformed. */
GB_API gb_sweep_result *gb_sweep_result_from_json(const json_t *doc);
/* DIR/sweep.json read and parsed: GB_ENOINPUT when missing, GB_EDATA when malformed. */
GB_API gb_sweep_result *gb_sweep_result_read(const char *dir);
/* The same for a file of that format (a checkpoint). */
GB_API gb_sweep_result *gb_sweep_result_read_file(const char *path);

/* Join the shards' results into one whole grid: the grids must be identical (same
 * base, axes, values, analysis options and shard count; GB_EDATA naming the first
 * difference), no point may appear twice (GB_EDATA) and together they must hold every
 * point (GB_EDATA naming the count and the first missing point). The merge of every
 * shard of a grid equals the unsharded run bit for bit. */
GB_API gb_sweep_result *gb_sweep_merge(const gb_sweep_result *const *parts, size_t n);

/* ---- the uncertainty of a sampled sweep (docs/uncertainty.md) ------------------------- */

/* The quantities propagated: the Index_TSA of the six bearing forces (N), of the TE
 * (m) and the efficiency, as sweep.json's points carry them. */
#define GB_SWEEP_QUANTITIES 8
/* "index_tsa.bearing_worm_x" ... "index_tsa.bearing_gear_z", "index_tsa.te",
 * "efficiency" (NULL beyond); its unit ("N", "m", ""); its value in a point's result. */
GB_API const char *gb_sweep_quantity_name(size_t q);
GB_API const char *gb_sweep_quantity_unit(size_t q);
GB_API double gb_sweep_quantity_value(const gb_contributions *c, size_t q);

/* Bootstrap resamples of the Sobol' indices' 95 % intervals, drawn from the design's
 * seed on stream GB_SAMPLE_STREAM_BOOT. */
#define GB_SWEEP_BOOTSTRAP 200

typedef struct gb_sweep_uq_quantity {
    gb_sample_band band;    /* over the LHS points, or over Saltelli's A and B rows */
    gb_sobol_result sobol;  /* Saltelli: the base samples used, mean, variance */
    double S[GB_SWEEP_MAX_FACTORS], ST[GB_SWEEP_MAX_FACTORS];       /* first-order, total */
    double S_lo[GB_SWEEP_MAX_FACTORS], S_hi[GB_SWEEP_MAX_FACTORS];  /* 95 % bootstrap */
    double ST_lo[GB_SWEEP_MAX_FACTORS], ST_hi[GB_SWEEP_MAX_FACTORS];
} gb_sweep_uq_quantity;

typedef struct gb_sweep_uncertainty {
    gb_sweep_design design;
    size_t n_factors;
    size_t points, failed;  /* points of the design, points that failed (left out) */
    int sobol;              /* 1: S and ST hold the indices (Saltelli) */
    gb_sweep_uq_quantity q[GB_SWEEP_QUANTITIES];
} gb_sweep_uncertainty;

/* Bands (and, for Saltelli, the indices) of every quantity of a sampled sweep's whole
 * result (one run, or the merge of its shards). Failed points and non-finite values are
 * left out (a Saltelli base sample with any of its d + 2 points so: all of them).
 * GB_EINVAL for a grid, or a result without every point of the design (a shard, a
 * checkpoint: merge first). */
GB_API int gb_sweep_uncertainty_compute(const gb_sweep_result *r, gb_sweep_uncertainty *out);


#ifdef __cplusplus
}
#endif
#endif
