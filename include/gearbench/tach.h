/* gearbench/tach.h — from a tachometer to the shaft angle (docs/tach.md):
 * pulse edges with sub-sample timing, missing/extra pulse checks, zebra-tape
 * geometry, instantaneous angular speed, theta(t) and its inverse, the transmission
 * error from two encoders, and the band-limited synthesis of pulse trains (used by
 * the numerical bench and by the test generators).
 * Angles in rad, times in s, speeds in rad/s unless a name says rpm. Times are counted
 * from the first sample of the channel (t = 0). Every function validates its
 * arguments, returns a gb_status code (constructors: NULL) and records a message with
 * gb_error_set; none prints. Thread safety: functions that take const objects may run
 * concurrently on one object; nothing keeps global state. */
#ifndef GEARBENCH_TACH_H
#define GEARBENCH_TACH_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- pulse edges (docs/tach.md) --------------------------------------------------------- */
typedef enum gb_edge_polarity { GB_EDGE_RISING = 0, GB_EDGE_FALLING = 1 } gb_edge_polarity;
typedef enum gb_edge_method {
    GB_EDGE_SINC = 0,   /* windowed-sinc reconstruction of the band-limited edge + Newton */
    GB_EDGE_LINEAR = 1  /* linear crossing between two samples (biased; for comparison) */
} gb_edge_method;

typedef struct gb_edge_options {
    double threshold;           /* channel units; NAN: automatic (see gb_edges_detect). A
                                   given threshold always wins: it is the level whose
                                   crossings are the edges, whatever the levels or the
                                   noise; nothing is refused for noise */
    double hysteresis;          /* fraction of the pulse span, [0, 0.5); default 0.1: a
                                   rising crossing of the threshold counts only after the
                                   signal was below threshold - hysteresis * span (falling:
                                   above threshold + hysteresis * span). The span is the
                                   difference of the two levels: the automatic ones, or,
                                   with a given threshold, the medians of the samples
                                   below and above it. Noise peaking at a (from either
                                   level) makes no false edge while a < the threshold's
                                   distance to each level, and no double edge while
                                   hysteresis * span > 2 a (noise of a fifth of the pulse
                                   height, threshold at mid-span: hysteresis > 0.4) */
    gb_edge_polarity polarity;  /* default rising */
    gb_edge_method method;      /* default GB_EDGE_SINC */
    int sinc_half_width;        /* taps on each side, [4, 64]; default 32. Kaiser window with
                                   beta = 2.5 + 0.165 * half_width. Measured on the default
                                   synthesised train (anti-alias cut-off 0.9 Nyquist) the
                                   sub-sample-phase error is ~5e-6 sample rms at 32 taps and
                                   ~2e-4 at 16; a linear crossing is ~3e-2 */
} gb_edge_options;

/* Defaults as documented above. */
GB_API void gb_edge_options_init(gb_edge_options *opt);

/* The two levels of a pulse train (channel units): the medians of the samples below
 * and above the two-cluster split (histogram based, robust to rare spikes). GB_EDATA
 * on NaN/Inf, a constant channel, or no two distinct levels (the clusters are not
 * separated by more than 6 times their spread: noise, not pulses). */
GB_API int gb_edges_levels(const double *x, size_t n, double *low, double *high);

/* Edge times (s, from the first sample at t = 0) of the pulse train x[n] sampled at
 * fs. `*times` is malloc'd (caller frees), ascending. The crossing of the threshold
 * is located between two samples, then (GB_EDGE_SINC) refined to the crossing of the
 * band-limited signal reconstructed from 2 sinc_half_width samples around it, by
 * Newton steps on the windowed-sinc interpolant and its derivative, bracketed by the
 * two samples so that it cannot run away. Edges closer than sinc_half_width samples
 * to either end of the record are not reported (they cannot be reconstructed).
 * GB_EDGE_FALLING finds the falling edges (those of -x), for negative-going pulses.
 * Threshold rules (docs/tach.md "Thresholds"):
 * - given: its crossings, with the hysteresis; nothing about the levels is refused.
 * - automatic: midway between the two levels of gb_edges_levels (any DC offset). An
 *   edge whose own step (the medians of the 8 samples 3 to 10 samples before and
 *   after it, when the neighbouring edges leave room) has its midpoint more than
 *   0.5 % of the span (plus 4 times that midpoint's noise) from the threshold is
 *   timed at that midpoint instead: levels that droop or wander (AC coupling) do not
 *   move the edges with the speed. When crossings are drifts of a level rather than
 *   steps (an AC-coupled level drooping through the threshold), or the samples hold
 *   no two distinct levels (AC-coupled spikes), each edge is found as a step of at
 *   least 0.3 of the channel's robust range (0.1 % to 99.9 % quantiles) across 5
 *   samples, whose own levels differ by that much and by 10 times their noise, timed
 *   at its own midpoint; re-armed once the signal is back below that midpoint by a
 *   quarter of the step (the hysteresis option is not used there; one-sample spikes
 *   are not steps). Limits: the level windows need pulses of at least 3 samples
 *   beyond the transition on each side; the automatic mode refuses Gaussian noise of
 *   more than ~1/6 of the span (give the threshold).
 * Note: the crossing of a band-limited pulse is shifted by the filter ringing of
 * neighbouring edges closer than the anti-alias filter's length; at steady speed
 * that is the same delay for every edge and cancels in every interval.
 * GB_EINVAL for bad options or fs; GB_EDATA when x holds NaN/Inf, is constant, has
 * (automatic threshold) neither two distinct levels nor two steps, or when no edge
 * of the polarity is found (the message names the threshold and the levels). */
GB_API int gb_edges_detect(const double *x, size_t n, double fs, const gb_edge_options *opt,
                    double **times, size_t *count);

/* ---- pulse irregularities (docs/tach.md) ------------------------------------------------ */
typedef enum gb_pulse_policy {
    GB_PULSES_REFUSE = 0,  /* any missing/extra pulse fails with GB_EDATA */
    GB_PULSES_REPAIR = 1   /* insert missing edges, drop extra ones; list every repair */
} gb_pulse_policy;

typedef enum gb_pulse_fix {
    GB_PULSE_INSERTED = 0,   /* a missing edge put in */
    GB_PULSE_REMOVED = 1     /* a spurious edge taken out */
} gb_pulse_fix;

typedef struct gb_pulse_repair {
    double time_s;           /* the edge inserted or removed, s */
    gb_pulse_fix kind;
} gb_pulse_repair;

typedef struct gb_pulse_report {
    size_t missing;          /* edges inserted (or that would be) */
    size_t extra;            /* edges removed (or that would be) */
    double first_bad_time;   /* s, start of the first irregular interval; NAN if none */
    size_t n_repairs;        /* every repair, in time order (REPAIR policy only) */
    gb_pulse_repair *repairs;/* [n_repairs]: owned by the tach for gb_tach_report; for
                                gb_pulses_check, by the caller (gb_pulse_report_clear) */
    size_t uneven;           /* irregular intervals accepted as the code wheel's own line
                                spacing (gb_pulses_check_wheel: they repeat one revolution
                                earlier or later); 0 from gb_pulses_check */
} gb_pulse_report;

/* Free a report's repair list filled by gb_pulses_check and zero it (first_bad_time
 * NAN); NULL: no-op. Not for the tach's own report (gb_tach_destroy frees that). */
GB_API void gb_pulse_report_clear(gb_pulse_report *report);

/* Each interval is measured in pulses of its neighbours' speed law: a locally linear
 * speed omega(t) (pulses/s) fitted to the 16 intervals around it (8 on each side,
 * shifted inwards at the record's ends; omega = 1 / interval at each interval's
 * midpoint, exact under a constant acceleration) by a resistant line (the medians of
 * the earlier and later halves) refined by least squares over the points within
 * tolerance / 2 of it; P = the integral of omega over the interval. |P - 1| <= tolerance
 * (a fraction in (0, 0.5); 0.35 is the usual value) is regular, so a run-up from near
 * standstill passes. A stretch of irregular intervals (less than two regular ones
 * apart) is judged between its anchors, the edges one regular interval outside it:
 * the law fitted outside the stretch puts N = round(P) pulses between the anchors
 * (|P - N| > tolerance: irregular), scaled to end on the far anchor; its N - 1
 * predicted edge times each keep the nearest candidate edge within tolerance of a
 * pulse (a true edge next to a glitch is the one kept), the candidates none keeps are
 * extra (REPAIR removes them) and the predicted times no candidate is near are
 * missing (REPAIR inserts them there, not evenly spaced when the speed changes). At
 * the record's ends, where one anchor is missing, the law runs outwards from the other
 * and nothing is inserted beyond the outermost candidate it keeps. A stretch that
 * would need both (an edge displaced, e.g. by half an interval) or no whole number of
 * pulses is irregular: GB_EDATA with both policies, the message naming the time, P,
 * the tolerance and the way out (--tolerance F, --threshold, --hysteresis). REFUSE
 * fails with GB_EDATA naming the first missing or extra pulse (time, P), the counts
 * and --repair-pulses, after filling *report with the counts. With REPAIR every
 * repair goes into report->repairs (time order; malloc'd: gb_pulse_report_clear); on
 * failure the list is empty. `*times` may be reallocated and `*count` changes with
 * REPAIR; report may be NULL. Fewer than 3 edges: nothing to check. */
GB_API int gb_pulses_check(double **times, size_t *count, gb_pulse_policy policy,
                    double tolerance, gb_pulse_report *report);

/* gb_pulses_check for a code wheel of `ppr` edges per revolution (ppr >= 2; 0 or 1:
 * exactly gb_pulses_check) whose line spacing errors repeat every revolution: an
 * irregular interval (P, as above) is the wheel's own line when the same line one
 * revolution earlier or later (the interval ppr before or after it) holds the same
 * number of pulses of its own neighbours' law, within tolerance / 2 of it (the speed
 * change between the two revolutions cancels out); it is then regular (counted in
 * report->uneven). Glitches and missing pulses do not repeat and are found as before;
 * a stretch to repair that holds such lines is predicted from the same lines one
 * revolution earlier (or later: the alignment that needs the fewest repairs), scaled
 * by the law to its anchors, so that the true edge next to a glitch is the one kept
 * there too. A line seen once only (a record shorter than two revolutions) cannot be
 * told from a fault and stays irregular. When the irregular intervals repeat at
 * another lag L within 10 % of ppr, the refusal says so: the wheel gives L edges per
 * revolution (--ppr L). GB_EINVAL for ppr < 0 or > 10000000. */
GB_API int gb_pulses_check_wheel(double **times, size_t *count, int ppr, gb_pulse_policy policy,
                          double tolerance, gb_pulse_report *report);

/* ---- zebra tape geometry (docs/tach.md, Resor et al. 2005) ------------------------------ */
/* Estimate the angular position of each stripe edge from `count` consecutive edge
 * times of a tape with `ppr` edges per revolution, by averaging each stripe's share of
 * the revolution time over every whole revolution (each interval is divided by the
 * time of the ppr intervals centred on it, so a steady speed drift does not bias the
 * shares; a speed modulation whose period is close to one revolution does).
 * stripe_angles[ppr]: angle of edge k relative to edge 0 (the first edge of `times`),
 * stripe_angles[0] = 0, increasing, < 2 pi. Needs at least 2 ppr + 1 edges (2 whole
 * revolutions; GB_EDATA), ppr >= 2 (GB_EINVAL).
 * What it removes: everything synchronous with that shaft is taken for tape geometry.
 * The mesh order is an order of both shafts (Z_w on the worm, Z_g on the gear) and so is
 * a once-per-worm-revolution speed fluctuation, so correcting either tape over its own
 * revolutions removes the mesh-order transmission error (docs/tach.md says so for the worm;
 * it holds for the gear too, see tests/test_te.c). For the TE, take the tapes' geometry
 * from a calibration recording (a coast-down or unloaded run: no TE, no synchronous
 * speed fluctuation; see gb_tape_match) or leave them uncorrected and say so. For the
 * IAS and the non-mesh orders the correction is what it should be. */
GB_API int gb_tape_estimate(const double *times, size_t count, int ppr, double *stripe_angles);

/* Find which stripe the first edge of `times` is, given stripe_angles[ppr] from a
 * calibration recording (as from gb_tape_estimate): the cyclic offset o in [0, ppr)
 * whose stripe widths best match (least squares) the interval shares measured in
 * `times` (at least 2 ppr + 1 edges). Edge 0 of `times` is then stripe o. For a nearly
 * ideal tape the offset is arbitrary and harmless (every offset corrects nearly
 * nothing). GB_EINVAL for bad angles (not increasing from 0, span >= 2 pi). */
GB_API int gb_tape_match(const double *stripe_angles, int ppr, const double *times, size_t count,
                  int *offset);

/* ---- shaft angle theta(t) (docs/tach.md) ------------------------------------------------ */
typedef struct gb_shaft_angle gb_shaft_angle;

/* Not-a-knot cubic spline through (t[k], theta[k]), both strictly increasing, n >= 4
 * (arrays copied). Fails with GB_EDATA when the spline is not monotone (checked
 * exactly, at each piece's derivative minimum), GB_EINVAL for n < 4 or data that are
 * not finite and strictly increasing. */
GB_API gb_shaft_angle *gb_shaft_angle_create(const double *t, const double *theta, size_t n);
GB_API void gb_shaft_angle_destroy(gb_shaft_angle *sa);
/* theta(t) (rad) and dtheta/dt (rad/s); t is clamped to the knot range; NAN for a NAN
 * t or a NULL sa. Thread-safe (binary search, no cached state). */
GB_API double gb_shaft_angle_at(const gb_shaft_angle *sa, double t);
GB_API double gb_shaft_angle_speed(const gb_shaft_angle *sa, double t);
/* The knot range (NAN for a NULL sa). Any output pointer may be NULL. */
GB_API void gb_shaft_angle_range(const gb_shaft_angle *sa, double *t0, double *t1,
                          double *theta0, double *theta1);
/* Inverse: t_out[i] = t with theta(t) = theta[i], for theta ascending (non-decreasing)
 * within the knot range (GB_EINVAL otherwise); walks the knots and solves each piece by
 * bracketed Newton from the cubic's third-order series reversion (one step on a real
 * shaft), to rounding level, O(m + n). t_out may not alias theta. Thread-safe. */
GB_API int gb_shaft_angle_times(const gb_shaft_angle *sa, const double *theta, size_t m, double *t_out);

/* ---- the tachometer: pulses -> checked edges -> angles -> theta(t), IAS -------- */
typedef struct gb_tach_options {
    int ppr;                      /* edges per revolution, > 0 */
    gb_edge_options edges;
    gb_pulse_policy policy;       /* default REFUSE */
    double tolerance;             /* pulse check tolerance, default 0.35 */
    int tape_correction;          /* estimate the stripe geometry from this signal (see
                                     gb_tape_estimate for what that removes); stripe 0 is
                                     then the edge after the stripe that deviates most from
                                     2 pi / ppr (the butt joint), so that revolution phase
                                     is repeatable across recordings of one tape */
    const double *tape_angles;    /* [ppr] stripe angles from a calibration, or NULL;
                                     matched with gb_tape_match; exclusive with
                                     tape_correction (GB_EINVAL). Not kept by the tach. */
} gb_tach_options;

/* Defaults as documented above; ppr is stored as given (0 allowed for callers that fill
 * it in later). */
GB_API void gb_tach_options_init(gb_tach_options *opt, int ppr);

typedef struct gb_tach gb_tach;

/* From a sampled pulse train: gb_edges_detect, then as gb_tach_from_edges. */
GB_API gb_tach *gb_tach_from_pulses(const double *x, size_t n, double fs, const gb_tach_options *opt);
/* From a list of edge times (s, strictly ascending, copied; GB_EDATA otherwise): the
 * pulse check with opt->policy (gb_pulses_check; its report, repairs included, is the
 * tach's: gb_tach_report), the tape geometry, the edge angles and the spline.
 * GB_EDATA with fewer than ppr + 1 edges (not one whole revolution) or fewer than 4. */
GB_API gb_tach *gb_tach_from_edges(const double *times, size_t n, const gb_tach_options *opt);
/* From a cumulative angle channel (rad, or encoder counts when counts_per_rev > 0),
 * sampled at fs; opt->ppr sets the number of knots per revolution of the spline: the
 * knots are where the angle crosses 2 pi k / ppr (absolute, found by cubic Hermite
 * inversion of the samples), so stripe 0 is the channel's angle 0 mod 2 pi. A channel
 * that decreases overall (a shaft turning the negative way) is negated: angles are
 * positive in the direction of rotation. The pulse check and tape options are not
 * used (the channel is taken as exact). GB_EDATA for NaN or an angle that goes back. */
GB_API gb_tach *gb_tach_from_angle(const double *angle, size_t n, double fs, double counts_per_rev,
                            const gb_tach_options *opt);
GB_API void gb_tach_destroy(gb_tach *tach);

/* Views owned by the tach (valid until gb_tach_destroy). A NULL tach gives 0, NULL or
 * NAN rather than a crash. */
GB_API size_t gb_tach_edge_count(const gb_tach *tach);
GB_API const double *gb_tach_edge_times(const gb_tach *tach);   /* [count] s */
GB_API const double *gb_tach_edge_angles(const gb_tach *tach);  /* [count] rad, from 0 */
GB_API const gb_shaft_angle *gb_tach_shaft_angle(const gb_tach *tach);
GB_API const gb_pulse_report *gb_tach_report(const gb_tach *tach);
/* Stripe angles used ([ppr], stripe 0 at 0), or NULL when the tape was taken as ideal. */
GB_API const double *gb_tach_stripe_angles(const gb_tach *tach);
/* The stripe of the first edge, [0, ppr): edge k is stripe (first + k) mod ppr. */
GB_API int gb_tach_first_stripe(const gb_tach *tach);
GB_API int gb_tach_ppr(const gb_tach *tach);
/* Mean speed over the whole record (first to last edge), rpm. */
GB_API double gb_tach_mean_rpm(const gb_tach *tach);

/* Elapsed-time IAS, one value per pulse interval: t_mid[i] (s) the interval's
 * midpoint, rpm[i] = (angle[i+1] - angle[i]) / (t[i+1] - t[i]) in rpm, with the stripe
 * angles when the tape is corrected. Arrays malloc'd, caller frees; *n = edges - 1. */
GB_API int gb_tach_ias(const gb_tach *tach, double **t_mid, double **rpm, size_t *n);

/* The uniform angle grid of whole revolutions the angle domain uses: theta_j =
 * theta_start + 2 pi j / S, j < revolutions * S, starting at the first edge of
 * stripe 0 that leaves `margin_s` seconds of signal before it, ending `margin_s`
 * before the last edge. `*t_query` (malloc'd) holds the time of each grid angle.
 * S >= 2, margin_s >= 0 (GB_EINVAL). GB_EDATA when not even one whole revolution fits. */
GB_API int gb_tach_angle_grid(const gb_tach *tach, size_t samples_per_rev, double margin_s,
                       double *theta_start, size_t *revolutions, double **t_query);

/* ---- transmission error from two encoders (paper Eq. 22, docs/tach.md) -------------- */
typedef struct gb_te_geometry {
    double pressure_angle_rad;    /* phi_n, (0, pi/2) */
    double lead_angle_rad;        /* lambda, (0, pi/2); NAN or 0: derived from the radii,
                                     tan(lambda) = Z_w R_g / (Z_g R_w) */
    double worm_radius_m, gear_radius_m;   /* R_w, R_g > 0 */
    int worm_starts, gear_teeth;           /* Z_w, Z_g >= 1 */
} gb_te_geometry;

/* The geometry's lead angle lambda in rad: lead_angle_rad, or when that is NAN or 0 the
 * one the radii give (gb_worm_lead_angle; NAN when they are not valid). */
GB_API double gb_te_lead_angle(const gb_te_geometry *g);

/* te(t_j) = cos(phi_n) sin(lambda) R_w theta_w(t_j) - cos(phi_n) cos(lambda) R_g theta_g(t_j)
 * at the times t_query[m] (from gb_tach_angle_grid of the worm), both angles measured
 * positive in their direction of rotation (as every tach is), the kinematic part
 * removed: te = cos(phi_n) cos(lambda) R_g (theta_w Z_w / Z_g - theta_g), which is Eq. 22
 * exactly when the lead angle agrees with the radii, then a least-squares line in t
 * removed (the tapes' arbitrary zeros). Sign: positive when the worm leads the gear,
 * i.e. the mesh compression delta = v . q of the model (docs/model.md) in all four
 * hand/rotation cases (with theta_w = C_R phi_w, theta_g = -C_H C_R phi_g the rotational
 * part of v . q is C1 R_w phi_w - C2 R_g phi_g for the positive angles phi). te[m] in m.
 * GB_EDATA when a t_query lies outside either tach's edge range. */
GB_API int gb_te_compute(const gb_tach *worm, const gb_tach *gear, const gb_te_geometry *geom,
                  const double *t_query, size_t m, double *te);

/* gb_te_compute a block of the grid at a time, for a grid too long to hold
 * (docs/tach.md, "The TE in bounded memory"); the same bits:
 *   create (the geometry checked as gb_te_compute checks it; NULL and the error when it
 *   is not valid); gb_te_stream_raw over the grid's blocks in order (times ascending
 *   across the calls): te[k] is Eq. 22 at t_query[k] BEFORE the line removal, and the
 *   first pass sums the least-squares line; gb_te_stream_line gives the line
 *   a + b (t - tc) of every value of that pass (GB_EINVAL for fewer than 2); after
 *   gb_te_stream_rewind, gb_te_stream_raw over the same blocks again gives the same
 *   values without summing, so that te - (a + b (t - tc)) is gb_te_compute's te to the
 *   bit. GB_EDATA from gb_te_stream_raw for a time outside either tach's edges. One
 *   thread per stream; the tachs must outlive it. */
typedef struct gb_te_stream gb_te_stream;
GB_API gb_te_stream *gb_te_stream_create(const gb_tach *worm, const gb_tach *gear,
                                         const gb_te_geometry *geom);
GB_API int gb_te_stream_raw(gb_te_stream *s, const double *t_query, size_t n, double *te);
GB_API int gb_te_stream_line(const gb_te_stream *s, double *a, double *b, double *tc);
GB_API void gb_te_stream_rewind(gb_te_stream *s);
GB_API void gb_te_stream_destroy(gb_te_stream *s);   /* NULL is a no-op */

/* ---- synthesis of band-limited pulse trains ---------------------------------------- */
/* The anti-alias filter of the synthesis: a Kaiser-windowed sinc (beta 8) of half-length
 * 32 output samples, cut-off bandwidth * fs / 2, unit DC gain. With bandwidth 0.9 its
 * response is below -80 dB from 0.493 fs on, so the sampled signal is band-limited. */
#define GB_PULSE_SYNTH_HALF_LENGTH 32
#define GB_PULSE_SYNTH_KAISER_BETA 8.0

typedef struct gb_pulse_synth_options {
    int ppr;                      /* edges of one polarity per revolution, [1, 1e6] */
    const double *stripe_angles;  /* [ppr] rising-edge angles (rad), increasing, spanning
                                     < 2 pi (taken relative to [0]); NULL: ideal 2 pi k/ppr */
    double duty;                  /* high fraction of each stripe, (0, 1); default 0.5 */
    double low, high;             /* levels, V; default 0 and 5 */
    double bandwidth;             /* anti-alias cut-off as a fraction of Nyquist, (0, 1]; 0.9 */
    double phase;                 /* shaft angle of the first rising edge of stripe 0 (rad) */
} gb_pulse_synth_options;

GB_API void gb_pulse_synth_options_init(gb_pulse_synth_options *opt, int ppr);

/* Synthesise what a DAQ with an ideal anti-alias filter records from a tape on a
 * shaft turning by theta(t): theta[k] sampled at theta_rate (Hz) from t = 0, out[n]
 * sampled at fs from t = 0 ((n-1)/fs must lie within the theta record). The ideal
 * square wave is formed with exact edge times (theta interpolated by cubic Hermite with
 * fourth-order slopes, extended linearly beyond the record so that the first and last
 * samples see every edge within the filter's reach), then filtered and sampled: out =
 * low + (high - low) * sum over edges of +-S(t_n - t_edge), S the filter's step
 * response (tabulated, 512 points per sample, Hermite-interpolated: ~1e-13 of the
 * span). A theta that decreases overall is negated (read in the direction of
 * rotation); one that goes back anywhere fails with GB_EDATA. If `edge_times` is not
 * NULL it receives the exact rising-edge times within [0, (n-1)/fs] (malloc'd, caller
 * frees; *n_edges their number, n_edges may be NULL): the truth the tests compare
 * against. Cost O(n + edges * 64). Thread-safe. */
GB_API int gb_pulse_synthesize(const double *theta, size_t n_theta, double theta_rate,
                        double *out, size_t n, double fs, const gb_pulse_synth_options *opt,
                        double **edge_times, size_t *n_edges);

/* gb_pulse_synthesize with theta given a block at a time, for a recording written as it
 * is integrated: the same out[n] to the bit, holding a few hundred samples and the
 * edges within the filter's reach instead of the records. theta is sampled at fs, its
 * n_theta samples (n_theta >= n, >= 3) known in number from the start; it must not
 * decrease (the direction of rotation is positive: a stream cannot negate a record it
 * has not seen whole; GB_EDATA naming the sample, as gb_pulse_synthesize's). A shaft at
 * rest at sample 0 (no slope to extend the record back with) makes the stream hold
 * theta until its end, as the whole synthesis needs its mean speed. Not thread-safe per
 * stream. */
typedef struct gb_pulse_stream gb_pulse_stream;
/* NULL after GB_EINVAL (bad options, n_theta < n or < 3) or GB_ENOMEM. */
GB_API gb_pulse_stream *gb_pulse_stream_create(size_t n_theta, double fs, size_t n,
                                        const gb_pulse_synth_options *opt);
/* The next m theta samples (all n_theta in total); GB_EDATA, GB_EINVAL past n_theta. */
GB_API int gb_pulse_stream_push(gb_pulse_stream *s, const double *theta, size_t m);
/* Copies up to max output samples that are final (the next ones in order) into out and
 * returns their number: every sample once the n_theta-th theta sample is pushed. */
GB_API size_t gb_pulse_stream_read(gb_pulse_stream *s, double *out, size_t max);
GB_API void gb_pulse_stream_destroy(gb_pulse_stream *s);   /* NULL: no-op */

#ifdef __cplusplus
}
#endif
#endif
