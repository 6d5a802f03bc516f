/* gearbench/tach.h — from a tachometer to the shaft angle (SPEC 3.1-3.3, 3.8):
 * pulse edges with sub-sample timing, missing/extra pulse checks, zebra-tape
 * geometry, instantaneous angular speed, theta(t) and its inverse, the transmission
 * error from two encoders, and the band-limited synthesis of pulse trains (used by
 * the numerical bench and by the test generators).
 * Angles in rad, times in s, speeds in rad/s unless a name says rpm. */
#ifndef GEARBENCH_TACH_H
#define GEARBENCH_TACH_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- pulse edges ------------------------------------------------------------ */
typedef enum gb_edge_polarity { GB_EDGE_RISING = 0, GB_EDGE_FALLING = 1 } gb_edge_polarity;
typedef enum gb_edge_method {
    GB_EDGE_SINC = 0,   /* windowed-sinc reconstruction of the band-limited edge + Newton */
    GB_EDGE_LINEAR = 1  /* linear crossing between two samples (biased; for comparison) */
} gb_edge_method;

typedef struct gb_edge_options {
    double threshold;           /* volts; NAN: automatic, midway between the two levels */
    double hysteresis;          /* fraction of the low-high span, [0, 0.5); default 0.1 */
    gb_edge_polarity polarity;  /* default rising */
    gb_edge_method method;      /* default GB_EDGE_SINC */
    int sinc_half_width;        /* taps on each side, [4, 64]; default 16 */
} gb_edge_options;

/* Defaults as documented above. */
void gb_edge_options_init(gb_edge_options *opt);

/* Edge times (s, from the first sample at t = 0) of the pulse train x[n] sampled at
 * fs. `*times` is malloc'd (caller frees), ascending. GB_EDATA when x holds NaN/Inf
 * or has no two distinct levels (no pulses). */
int gb_edges_detect(const double *x, size_t n, double fs, const gb_edge_options *opt,
                    double **times, size_t *count);

/* ---- pulse irregularities ------------------------------------------------------- */
typedef enum gb_pulse_policy {
    GB_PULSES_REFUSE = 0,  /* any missing/extra pulse fails with GB_EDATA */
    GB_PULSES_REPAIR = 1   /* insert missing edges, drop extra ones; report both */
} gb_pulse_policy;

typedef struct gb_pulse_report {
    size_t missing;          /* edges inserted (or that would be) */
    size_t extra;            /* edges removed (or that would be) */
    double first_bad_time;   /* s, time of the first irregular interval; NAN if none */
} gb_pulse_report;

/* An interval is irregular when it is far (tolerance, default 0.35 as a fraction)
 * from the median of its neighbours: about k times longer -> k-1 missing pulses, a
 * short pair summing to one interval -> one extra pulse. `*times` may be
 * reallocated, `*count` changes with REPAIR. */
int gb_pulses_check(double **times, size_t *count, gb_pulse_policy policy,
                    double tolerance, gb_pulse_report *report);

/* ---- zebra tape geometry (Resor et al. 2005) ---------------------------------- */
/* Estimate the angular position of each stripe edge from `count` consecutive edge
 * times of a tape with `ppr` edges per revolution, by averaging each stripe's share
 * of the revolution time over every whole revolution. stripe_angles[ppr]: angle of
 * edge k relative to edge 0 of the first revolution, stripe_angles[0] = 0,
 * increasing, < 2 pi. Needs at least 2 whole revolutions (GB_EDATA). */
int gb_tape_estimate(const double *times, size_t count, int ppr, double *stripe_angles);

/* Find which stripe the first edge of `times` is, given stripe angles from a
 * calibration recording: the cyclic offset whose interval pattern best matches. */
int gb_tape_match(const double *stripe_angles, int ppr, const double *times, size_t count,
                  int *offset);

/* ---- shaft angle theta(t) ------------------------------------------------------- */
typedef struct gb_shaft_angle gb_shaft_angle;

/* Smooth cubic spline through (t[k], theta[k]), both strictly increasing, n >= 4.
 * Fails with GB_EDATA when the spline is not monotone (checked at its extrema). */
gb_shaft_angle *gb_shaft_angle_create(const double *t, const double *theta, size_t n);
void gb_shaft_angle_destroy(gb_shaft_angle *sa);
/* theta(t) and dtheta/dt; t is clamped to the knot range. Thread-safe. */
double gb_shaft_angle_at(const gb_shaft_angle *sa, double t);
double gb_shaft_angle_speed(const gb_shaft_angle *sa, double t);
/* The knot range. */
void gb_shaft_angle_range(const gb_shaft_angle *sa, double *t0, double *t1,
                          double *theta0, double *theta1);
/* Inverse: t_out[i] = t with theta(t) = theta[i], for theta ascending within the
 * range (GB_EINVAL otherwise); Newton on the spline, O(m + n). Thread-safe. */
int gb_shaft_angle_times(const gb_shaft_angle *sa, const double *theta, size_t m, double *t_out);

/* ---- the tachometer: pulses -> checked edges -> angles -> theta(t), IAS -------- */
typedef struct gb_tach_options {
    int ppr;                      /* edges per revolution, > 0 */
    gb_edge_options edges;
    gb_pulse_policy policy;       /* default REFUSE */
    double tolerance;             /* pulse check tolerance, default 0.35 */
    int tape_correction;          /* estimate the stripe geometry from this signal */
    const double *tape_angles;    /* [ppr] stripe angles from a calibration, or NULL */
} gb_tach_options;

void gb_tach_options_init(gb_tach_options *opt, int ppr);

typedef struct gb_tach gb_tach;

/* From a sampled pulse train. */
gb_tach *gb_tach_from_pulses(const double *x, size_t n, double fs, const gb_tach_options *opt);
/* From a list of edge times (s, ascending). */
gb_tach *gb_tach_from_edges(const double *times, size_t n, const gb_tach_options *opt);
/* From a cumulative angle channel (rad, or encoder counts when counts_per_rev > 0),
 * sampled at fs; opt->ppr sets the number of knots per revolution of the spline. */
gb_tach *gb_tach_from_angle(const double *angle, size_t n, double fs, double counts_per_rev,
                            const gb_tach_options *opt);
void gb_tach_destroy(gb_tach *tach);

/* Views owned by the tach. */
size_t gb_tach_edge_count(const gb_tach *tach);
const double *gb_tach_edge_times(const gb_tach *tach);   /* [count] s */
const double *gb_tach_edge_angles(const gb_tach *tach);  /* [count] rad, from 0 */
const gb_shaft_angle *gb_tach_shaft_angle(const gb_tach *tach);
const gb_pulse_report *gb_tach_report(const gb_tach *tach);
/* Stripe angles used ([ppr]), or NULL when the tape was taken as ideal. */
const double *gb_tach_stripe_angles(const gb_tach *tach);
int gb_tach_ppr(const gb_tach *tach);
/* Mean speed over the whole record, rpm. */
double gb_tach_mean_rpm(const gb_tach *tach);

/* Elapsed-time IAS, one value per pulse interval: t_mid[i] (s) the interval's
 * midpoint, rpm[i]. Arrays malloc'd, caller frees; *n = edges - 1. */
int gb_tach_ias(const gb_tach *tach, double **t_mid, double **rpm, size_t *n);

/* The uniform angle grid of whole revolutions the angle domain uses: theta_j =
 * theta_start + 2 pi j / S, j < revolutions * S, starting at the first edge of
 * stripe 0 that leaves `margin_s` seconds of signal before it, ending `margin_s`
 * before the last edge. `*t_query` (malloc'd) holds the time of each grid angle.
 * GB_EDATA when not even one whole revolution fits. */
int gb_tach_angle_grid(const gb_tach *tach, size_t samples_per_rev, double margin_s,
                       double *theta_start, size_t *revolutions, double **t_query);

/* ---- transmission error from two encoders (paper Eq. 22, SPEC 3.8) -------------- */
typedef struct gb_te_geometry {
    double pressure_angle_rad, lead_angle_rad;
    double worm_radius_m, gear_radius_m;
    int worm_starts, gear_teeth;
} gb_te_geometry;

/* te(t_j) = cos(phi_n) sin(lambda) R_w theta_w(t_j) - cos(phi_n) cos(lambda) R_g theta_g(t_j)
 * at the times t_query[m] (from gb_tach_angle_grid of the worm), both angles measured
 * positive in their direction of rotation, the kinematic part and the mean removed
 * (a least-squares line in t). Sign: positive when the worm leads the gear, i.e. the
 * mesh compression delta of the model (SPEC section 4) in all four hand/rotation
 * cases. te[m] in m. */
int gb_te_compute(const gb_tach *worm, const gb_tach *gear, const gb_te_geometry *geom,
                  const double *t_query, size_t m, double *te);

/* ---- synthesis of band-limited pulse trains ---------------------------------------- */
typedef struct gb_pulse_synth_options {
    int ppr;                      /* edges of one polarity per revolution */
    const double *stripe_angles;  /* [ppr] rising-edge angles (rad), NULL: ideal 2 pi k/ppr */
    double duty;                  /* high fraction of each stripe, (0, 1); default 0.5 */
    double low, high;             /* levels, V; default 0 and 5 */
    double bandwidth;             /* anti-alias cut-off as a fraction of Nyquist, (0, 1]; 0.9 */
    double phase;                 /* shaft angle of the first rising edge of stripe 0 (rad) */
} gb_pulse_synth_options;

void gb_pulse_synth_options_init(gb_pulse_synth_options *opt, int ppr);

/* Synthesise what a DAQ with an ideal anti-alias filter records from a tape on a
 * shaft turning by theta(t): theta[k] sampled at theta_rate (Hz) from t = 0, out[n]
 * sampled at fs from t = 0 (n/fs must lie within the theta record). The ideal square
 * wave is formed with exact edge times (theta interpolated by cubic Hermite), then
 * filtered by a windowed-sinc low-pass and sampled, edge by edge. If `edge_times`
 * is not NULL it receives the exact rising-edge times (malloc'd, caller frees): the
 * truth the tests compare against. */
int gb_pulse_synthesize(const double *theta, size_t n_theta, double theta_rate,
                        double *out, size_t n, double fs, const gb_pulse_synth_options *opt,
                        double **edge_times, size_t *n_edges);

#ifdef __cplusplus
}
#endif
#endif
