/* gearbench/validate.h — validation campaigns (docs/validate.md, paper section 5.2 and
 * Fig. 13): a campaign file ties bench recordings to model runs; every bench recording
 * and the simulation of its operating point go through the same measurement chain
 * (IAS, angle domain, TSA, orders, Index_TSA, TE from the two encoders), then
 *   check 1 compares TSA shapes (TE and paired channels: correlation, normalised RMS
 *          difference, circular shift) and
 *   check 2 compares the Index_TSA series over speed (at each torque) and over torque
 *          (at each speed) of the paired channels, each normalised by its maximum;
 * and the paper's findings are tested on experiment and model. The run computes in
 * memory; results.json, the CSV tables and report.html are written by the report
 * layer (gearbench/results.h: gb_validation_json, gb_validate_to_dir, ...).
 *
 * Objects: gb_campaign (the parsed file, plain read-only data once loaded),
 * gb_validation (every number of a run, read-only).
 * Errors: GB_ENOINPUT (a file cannot be opened), GB_ECONFIG (the campaign is wrong:
 * messages read "FILE:LINE: ..."), GB_EDATA (a recording cannot be processed: the
 * message names the test and the file), GB_ECANTCREAT / GB_EIO (outputs), GB_ECHECK
 * (everything ran, some check failed its tolerance). Nothing here prints.
 * Thread safety: a loaded campaign and a finished validation may be read from any
 * thread; gb_validate_run uses OpenMP itself (FFTW planning is serialised inside
 * the library, so it may run beside other library calls). */
#ifndef GEARBENCH_VALIDATE_H
#define GEARBENCH_VALIDATE_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/insights.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/progress.h"
#include "gearbench/tach.h"

#ifdef __cplusplus
extern "C" {
#endif

/* results.json "schema_version" */
#define GB_RESULTS_SCHEMA_VERSION 1
/* orders 0..GB_RESULTS_MAX_ORDER of every TSA go to results.json and the report */
#define GB_RESULTS_MAX_ORDER 40
/* a test's declared worm_speed_rpm must be within this fraction of the mean speed the
 * bench recording's worm tach measures over the analysed revolutions, else the test
 * fails (its "speed" check, with both numbers) */
#define GB_SPEED_CHECK_TOLERANCE 0.02

/* ---- tolerances ([tolerances] section) ------------------------------------------ */
/* A NAN tolerance is not judged: the metric is reported only (key value "none"). */
typedef struct gb_tolerances {
    double te_correlation_min;        /* check 1, TE: pass when correlation >= this (0.8) */
    double te_nrmse_max;              /* check 1, TE: pass when nrmse <= this (0.2) */
    double channel_correlation_min;   /* check 1, paired channels (NAN: not judged) */
    double channel_nrmse_max;         /* check 1, paired channels (NAN: not judged) */
    double trend_agreement_min;       /* check 2: fraction of successive changes of
                                         the same sign >= this (0.5) */
    double normalized_difference_max; /* check 2: max |exp_n - num_n| <= this (0.4) */
    double te_magnitude_ratio_max;    /* check 1, TE: the rms of the two TE TSAs within this
                                         factor of each other, max(r, 1/r) <= this (2): the
                                         TE is the one quantity bench and model share in
                                         metres; an uncalibrated worm tape fails it */
    double torque_deviation_max;      /* the declared gear_torque_Nm against the recording's
                                         /meta torque_Nm (where it has one): pass when
                                         |recorded - declared| <= max(this * |declared|,
                                         torque_deviation_floor_Nm) (0.05) */
    double torque_deviation_floor_Nm; /* the absolute part of that tolerance, N m (0.2): a
                                         torque transducer's zero error at light load */
    double channel_magnitude_ratio_max; /* check 1, a pair with a housing FRF ([housing]):
                                         the rms of the bench TSA and of the model's through
                                         the FRF within this factor, max(r, 1/r) <= this
                                         (NAN, the default: reported, not judged) */
    /* check 3 on the run-up tests (docs/validate.md "Check 3"): */
    double runup_correlation_min;     /* the Pearson correlation over speed of the bench's
                                         and the model's order cut, each divided by its
                                         median, >= this (0.9) */
    double runup_peak_speed_max;      /* |rpm_bench / rpm_model - 1| of the cut's resonance
                                         peak <= this (0.05) */
    double runup_peak_ratio_max;      /* the peaks' heights over their cuts' medians within
                                         this factor of each other, max(r, 1/r) (2) */
} gb_tolerances;

/* The documented defaults above. */
GB_API void gb_tolerances_init(gb_tolerances *tol);

/* ---- a measured housing FRF ([housing], docs/validate.md) ------------------------ */
/* The accelerance H(f) ((m/s^2)/N, the bench channel's unit per newton) from a model
 * bearing force to a bench channel, as an impact-hammer tap test measures it, for the
 * input e^{+j 2 pi f t}. CSV: '#' comment lines and blank lines are skipped; a header
 * 'frequency_Hz,real,imag' (or 'frequency_Hz,magnitude,phase_deg' / 'phase_rad'; the
 * names are case-insensitive, 'freq_hz', 're', 'im', 'mag' also do), then one line per
 * frequency, frequencies >= 0 strictly increasing, every value finite, at least two
 * lines. Errors: GB_ECONFIG "NAME:LINE: problem", GB_ENOINPUT (cannot open), GB_ENOMEM.
 * The object is read-only once made: any thread may evaluate it. */
typedef struct gb_housing_frf gb_housing_frf;
GB_API gb_housing_frf *gb_housing_frf_load(const char *path);
/* The same from text[size] in memory (it need not be NUL-terminated); `name` for the
 * messages. */
GB_API gb_housing_frf *gb_housing_frf_parse(const char *text, size_t size, const char *name);
/* H(f), linear in the real and imaginary parts between the two lines around f (exact
 * on a line); GB_EINVAL when f lies outside [first line, last line]. */
GB_API int gb_housing_frf_eval(const gb_housing_frf *h, double f, double *re, double *im);
/* The number of lines, and the first and last frequency (either pointer may be NULL). */
GB_API size_t gb_housing_frf_lines(const gb_housing_frf *h, double *f_lo, double *f_hi);
GB_API void gb_housing_frf_destroy(gb_housing_frf *h);   /* NULL is a no-op */

/* ---- the campaign file ------------------------------------------------------------ */
typedef struct gb_campaign_test {
    char *name;             /* from the section header [test NAME], unique */
    char *recording;        /* the bench recording, resolved against the campaign folder */
    double worm_speed_rpm;  /* > 0 */
    double gear_torque_Nm;  /* >= 0, resistant torque on the gear */
    double from_s, to_s;    /* analyse only the bench revolutions within [from_s, to_s]
                               (s from the recording's first sample); keys from_s, to_s;
                               default 0 and INFINITY */
    int line;               /* line of the [test NAME] header */
    int recording_line, speed_line, torque_line;   /* line of each key */
    int from_line, to_line;                        /* 0: not given */
    double speed_ripple_pct;   /* the bench motor's speed ripple at this test (keys
                                  speed_ripple_pct, peak % of the speed, [0, 50], and
                                  speed_ripple_order, worm orders > 0; both or neither):
                                  the model is simulated with it (docs/validate.md); NAN
                                  when not given: the parameter file's ripple */
    double speed_ripple_order;
    int ripple_line;           /* line of speed_ripple_pct, 0: not given */
    int ripple_order_line;
    /* run-up tests (docs/validate.md "Run-up tests"): key kind = steady (default) |
     * runup, or a speed_profile (which makes the test a run-up) */
    int runup;              /* 1: a run-up test (check 3); 0: steady (checks 1 and 2) */
    char *speed_profile;    /* the model's speed law: "ramp:RPM0:RPM1:SECONDS" or a CSV
                               file (resolved against the campaign folder; docs/model.md),
                               NULL: fitted to the bench recording's worm tach */
    int kind_line, speed_profile_line;             /* 0: not given */
} gb_campaign_test;

typedef struct gb_campaign_pair {
    char *bench;            /* channel of the bench recordings (the key) */
    char *model;            /* channel of the simulated recording (the value) */
    int line;
    char direction;         /* 'x', 'y', 'z' from the model channel bearing_BODY_D,
                               0 when it is not a bearing force */
    int body;               /* 0 worm, 1 gear, -1 not a bearing force */
    char *housing;          /* [housing] BENCH = FRF file: resolved path, or NULL */
    int housing_line;       /* 0: no FRF for this pair */
    gb_housing_frf *frf;    /* loaded with the campaign, or NULL: the model's channel is
                               compared through it (docs/validate.md) */
} gb_campaign_pair;

/* Everything a campaign file says. Keys (values in the file's units):
 * [campaign] name, description, params (default: gb_params_default_path), tach_worm
 * (default "tach_worm"), tach_gear ("tach_gear"), worm_ppr / gear_ppr (default: the
 * bench channel's ppr attribute, else the params' [simulation]; when given they also
 * set the model's tapes), samples_per_rev (1024, even, [16, 65536]), tape_calibration
 * (a recording: coast-down or unloaded run whose worm tape geometry corrects the bench
 * worm tape, docs/tach.md), gear_tape_correction (yes/no, default no: needs two gear
 * revolutions per recording), sim_duration_s (default the params' duration_s; see
 * gb_test_result.sim_duration_s),
 * pulses (repair | refuse, default repair; repair_pulses = yes|no says the same, the
 * CLI's --repair-pulses), and the tach options of docs/tach.md for both tachs of the
 * bench recordings: threshold (channel units; an explicit level always wins),
 * hysteresis ([0, 0.5), 0.1), edges (rising | falling), tolerance ((0, 0.5), 0.35),
 * ppr_override (yes/no: a worm_ppr/gear_ppr that contradicts the channel's ppr
 * attribute is refused with GB_ECONFIG unless yes). An unknown key is refused with the
 * nearest known one ("did you mean ...?").
 * [tolerances] the fields of gb_tolerances by name ("none" disables one).
 * [pairs] BENCH_CHANNEL = MODEL_CHANNEL, at least one; model channels are those of
 * gb_simulate (bearing_worm_x ... torque_worm, not the tach channels).
 * [report] spectra = linear (default: amplitudes in the channels' units) | db (dB re
 * 1 of the channel's unit).
 * [housing] BENCH_CHANNEL = FRF file (optional, one per pair at most; the key must be a
 * bench channel of [pairs]): the measured path from the model's force to that channel
 * (gb_housing_frf); loaded here, GB_ECONFIG "FILE:LINE: ..." for a bad file. The
 * [tolerances] key channel_magnitude_ratio_max judges such pairs' magnitude ratio.
 * [test NAME] recording, worm_speed_rpm, gear_torque_Nm (all three required), from_s,
 * to_s (optional: part of the recording), speed_ripple_pct and speed_ripple_order
 * (optional, together: the motor's speed ripple the bench ran with, which the model of
 * the test then has). The declared speed is checked against the
 * recording (GB_SPEED_CHECK_TOLERANCE), the declared torque against the recording's
 * /meta torque_Nm where it has one (torque_deviation_max, torque_deviation_floor_Nm).
 * Paths are relative to the campaign file's folder. */
typedef struct gb_campaign {
    char *path;               /* the campaign file as given */
    char *name;               /* default: the file name without extension */
    char *description;        /* "" when absent */
    char *params_path;        /* resolved parameter file */
    int params_line;          /* 0 when the default was used */
    gb_params params;         /* loaded from params_path, then --set (gb_campaign_set) */
    char *tach_worm, *tach_gear;
    int tach_worm_line, tach_gear_line;   /* 0: default name */
    int worm_ppr, gear_ppr;   /* 0 = not given */
    size_t samples_per_rev;
    char *tape_calibration;   /* resolved path, or NULL */
    int tape_calibration_line;
    int gear_tape_correction;
    double sim_duration_s;    /* > 0, or NAN: the params' duration_s */
    gb_pulse_policy pulses;   /* key pulses = repair (default: missing/extra pulses are
                                 repaired and reported) | refuse */
    double threshold;         /* NAN: automatic */
    double hysteresis;        /* 0.1 */
    int falling;              /* edges = falling */
    double tolerance;         /* pulse check, 0.35 */
    int ppr_override;
    int worm_ppr_line, gear_ppr_line;   /* 0: not given */
    gb_tolerances tol;
    int tolerance_line[9];    /* line of each tolerance key in gb_tolerances order, 0 = default */
    size_t n_pairs;
    gb_campaign_pair *pairs;
    size_t n_tests;
    gb_campaign_test *tests;  /* in file order */
    int spectra_db;           /* [report] spectra = db: order spectra in dB re 1 unit
                                 (0: linear, the default) */
    int housing_section_line; /* line of [housing], 0 when absent */
    int channel_magnitude_ratio_line;   /* line of that tolerance, 0 = default */
    /* run-up tests: kept apart from tests[] (which holds the steady tests only, for
     * checks 1 and 2 and everything built on them) */
    size_t n_runups;
    gb_campaign_test *runups; /* in file order */
    size_t n_runup_orders;    /* [campaign] runup_orders = 1x,2x (default): multiples of */
    double runup_orders[8];   /*   the mesh order Z_w whose cuts check 3 compares */
    int runup_orders_line;
    int runup_tolerance_line[3];   /* runup_correlation_min, _peak_speed_max, _peak_ratio_max */
    double line_frequency_hz; /* [campaign] line_frequency_hz: the mains frequency whose
                                 multiples a bench picks up; check 3 leaves out the speeds
                                 where a cut's order meets one (NAN: none, the default) */
    int line_frequency_line;
} gb_campaign;

/* Parse a campaign (libinih, line numbers kept per key) and load its parameter file.
 * Checks every key's value, required keys, duplicate tests and pairs, unknown
 * sections and keys, model channel names; GB_ECONFIG "FILE:LINE: problem" for each,
 * GB_ENOINPUT when the file (or the parameter file) cannot be opened. Recordings are
 * not opened here (see gb_campaign_check_inputs). NULL on error. */
GB_API gb_campaign *gb_campaign_load(const char *path);
GB_API void gb_campaign_destroy(gb_campaign *c);   /* NULL is a no-op */

/* Apply a model parameter override "section.key=value" (gb_params_set) to the
 * campaign's parameters; GB_ECONFIG naming the assignment. Operation keys are
 * overridden per test anyway. */
GB_API int gb_campaign_set(gb_campaign *c, const char *assignment);

/* Keep only the tests named (in the campaign's order); GB_ENOTFOUND naming the first
 * unknown name and listing the tests; GB_EINVAL for n == 0 or a repeated name. */
GB_API int gb_campaign_select(gb_campaign *c, const char *const *names, size_t n);

/* Every recording (and the tape calibration) exists and is readable: GB_ENOINPUT
 * "FILE:LINE: test 'x': cannot open 'bench/x.h5': No such file or directory". */
GB_API int gb_campaign_check_inputs(const gb_campaign *c);

/* ---- results ------------------------------------------------------------------------ */
/* One recording through the chain (same code for bench and model). */
typedef struct gb_run_result {
    gb_chain_result *chain;   /* owned: worm tach, angle grid, TSA/orders/index of the
                                 paired channels in [pairs] order */
    gb_tach *gear_tach;       /* owned */
    int worm_ppr, gear_ppr;   /* tapes used */
    size_t te_revolutions;    /* worm revolutions inside both tachs' edge range */
    double *te_tsa;           /* [S] m, TSA of the TE (docs/tach.md sign: + when the worm leads) */
    double *te_orders;        /* [S/2] m */
    double te_index;          /* te_orders[mesh_order] */
    double *ias_t, *ias_rpm;  /* [n_ias] worm IAS: interval midpoints (s) and rpm */
    size_t n_ias;
    double gear_mean_rpm;
} gb_run_result;
/* The analysed revolutions are chain->revolutions, from chain->first_edge_s to
 * chain->last_edge_s; every pulse repair is in gb_tach_report(chain->tach) and
 * gb_tach_report(gear_tach). */

typedef struct gb_pair_result {
    double index_exp, index_num;  /* Index_TSA: bench unit (m/s^2), model unit (N) */
    gb_shape_metrics shape;       /* check 1 on the two TSAs */
    int shape_pass;               /* 1 pass, 0 fail, -1 not judged (tolerance NAN or
                                     a constant TSA) */
    /* with a housing FRF for the pair (else magnitude_ratio NAN, housing_orders 0): the
     * model's TSA, orders and index are those of its bearing force through the FRF */
    double magnitude_ratio;       /* rms(bench TSA) / rms(model TSA through the FRF), both
                                     zero-mean */
    int magnitude_pass;           /* against channel_magnitude_ratio_max: 1, 0, -1 not judged */
    double bench_rate_Hz;         /* the bench channel's sample rate: orders above its
                                     Nyquist frequency are not compared */
    size_t housing_orders;        /* the model's orders 1..housing_orders went through the
                                     FRF, the others (and the mean) are set to 0 */
} gb_pair_result;

typedef struct gb_test_result {
    const gb_campaign_test *test; /* borrowed from the campaign */
    gb_run_result exp, num;       /* bench and model */
    gb_shape_metrics te;          /* check 1 on the TE */
    double *te_exp_n, *te_num_n;  /* [S] exp TE zero-mean unit-peak, num the same and
                                     aligned by te.shift_samples (what Fig. 23 plots) */
    double te_magnitude_ratio;    /* rms(exp TE TSA) / rms(num TE TSA), both zero-mean */
    int te_correlation_pass, te_nrmse_pass, te_magnitude_pass;   /* 1, 0, -1 not judged */
    double measured_rpm;          /* the bench worm tach's mean speed over the analysed
                                     revolutions (exp.chain->mean_rpm) */
    int speed_pass;               /* |measured / declared - 1| <= GB_SPEED_CHECK_TOLERANCE:
                                     1, else 0 (the test fails: its recording is not at
                                     the operating point the model simulates) */
    char speed_note[256];         /* the failure with both numbers, or "" */
    double recorded_torque_Nm;    /* the bench recording's /meta torque_Nm, NAN when it has
                                     none */
    double torque_tolerance_Nm;   /* max(torque_deviation_max * |declared|,
                                     torque_deviation_floor_Nm); NAN when both are none */
    int torque_pass;              /* |recorded - declared| <= torque_tolerance_Nm: 1, 0 (the
                                     test fails: the recording is not at the declared
                                     torque), -1 not judged (no /meta torque_Nm, or both
                                     tolerances none) */
    char torque_note[256];        /* the failure with both numbers, or "" */
    int pass;                     /* the speed check, the torque check (when judged) and
                                     every judged check 1 metric of this test passed */
    gb_pair_result *pairs;        /* [campaign->n_pairs] */
    size_t n_line_orders;         /* with the campaign's line_frequency_hz: the worm orders
                                     on a line harmonic (gb_validate's line rule, the fit's
                                     too: |k f_w - m line| < f_w / R for the bench's mean
                                     speed f_w and R revolutions), left out of the channel
                                     pairs' check 1 on both sides; 0 without */
    size_t *line_orders;          /* [n_line_orders] ascending, or NULL */
    gb_contributions contrib;     /* the model's force contributions at this point (paper
                                     Table 8; gb_contributions_analyse of the simulation) */
    double sim_duration_s;        /* recorded simulation length: sim_duration_s (or the
                                     params' duration_s), lengthened when shorter than 1.1
                                     gear revolutions + 2 worm revolutions + 0.05 s (the
                                     gear tach needs a whole revolution of its tape) */
    double seconds_bench, seconds_sim, seconds_model;   /* wall time per phase */
} gb_test_result;

typedef enum gb_series_kind {
    GB_SERIES_SPEED = 0,   /* over worm speed at one torque (paper Figs. 15-18) */
    GB_SERIES_TORQUE = 1   /* over torque at one speed (Figs. 20-22) */
} gb_series_kind;

typedef struct gb_series_pair {
    double *exp, *num;         /* [n] Index_TSA of the pair along the series */
    double *exp_n, *num_n;     /* [n] each divided by its maximum */
    gb_trend_metrics trend;
    int agreement_pass, difference_pass, pass;   /* 1, 0, -1 not judged */
} gb_series_pair;

typedef struct gb_series_result {
    gb_series_kind kind;
    double fixed;              /* the torque (N m) of a speed series, the speed (rpm)
                                  of a torque series */
    size_t n;                  /* >= 2 tests */
    size_t *tests;             /* [n] indices into gb_validation.tests, ascending x */
    double *x;                 /* [n] speeds (rpm) or torques (N m) */
    gb_series_pair *pairs;     /* [campaign->n_pairs] */
} gb_series_result;

typedef enum gb_finding_verdict {
    GB_FINDING_UNKNOWN = -1,   /* cannot be told from this campaign */
    GB_FINDING_FAILS = 0,
    GB_FINDING_HOLDS = 1
} gb_finding_verdict;

typedef struct gb_finding {
    const char *id;            /* "index_rises_with_speed", "y_largest", "friction_x_not_z" */
    const char *statement;     /* the paper's claim, one sentence */
    gb_finding_verdict exp, num;
    char exp_detail[1024];     /* the numbers behind each verdict */
    char num_detail[1024];
} gb_finding;

#define GB_FINDINGS 3

/* ---- check 3: run-up tests (docs/validate.md "Check 3") ------------------------------ */
/* One order cut compared: order `order` (per worm revolution) of a channel pair (or of
 * the TE) over the common speed grid of its run-up. */
typedef struct gb_runup_cut {
    size_t pair;                  /* index into campaign->pairs; n_pairs: the TE (m, from
                                     the two tachs: a recording with the gear tach) */
    double multiple, order;       /* order = multiple * Z_w */
    double *exp, *num;            /* [n_grid] the cuts on the grid, each channel's unit */
    double exp_median, num_median;/* the medians over the grid (the normalisation) */
    double correlation;           /* Pearson correlation of exp and num over the grid */
    int correlation_pass;         /* 1, 0, -1 not judged */
    int exp_peak, num_peak;       /* 1: the cut has a resonance peak in range */
    double exp_peak_rpm, num_peak_rpm;       /* its speed (NAN: none) */
    double exp_peak_ratio, num_peak_ratio;   /* its height over the cut's median */
    double peak_speed_difference; /* |exp_peak_rpm / num_peak_rpm - 1|, NAN unless both */
    double peak_ratio;            /* max(r, 1/r), r = exp_peak_ratio / num_peak_ratio */
    int peak_speed_pass, peak_ratio_pass;   /* 1, 0 (also: a peak on one side only), -1 */
    char peak_note[320];          /* "no resonance in range", or what was found */
    unsigned char *excluded;      /* [n_grid] 1: the grid point is left out of every metric
                                     (the order's frequency within the cut's resolution of a
                                     multiple of the campaign's line_frequency_hz) */
    size_t n_used;                /* grid points the metrics use */
    size_t n_exp_peaks;           /* resonance peaks on the bench cut (the matched one and
                                     any others, which the note names but do not fail) */
} gb_runup_cut;

typedef struct gb_runup_result {
    const gb_campaign_test *test; /* borrowed from the campaign (campaign->runups) */
    char speed_law[160];          /* the model's law: the campaign's speed_profile or the
                                     ramp fitted to the worm tach ("ramp:V0:V1:T") */
    int law_from_tach;            /* 1: fitted to the tach */
    double law_rms_rpm;           /* rms of the tach's window speeds about that ramp */
    double exp_min_rpm, exp_max_rpm;   /* bench worm speed over the analysed revolutions */
    double num_min_rpm, num_max_rpm;   /* model */
    double duration_s;            /* the bench recording's length, simulated as long */
    size_t n_grid;
    double *rpm;                  /* [n_grid] the common speed grid, ascending */
    size_t n_cuts;                /* (n_pairs, + 1 with the TE) times n_runup_orders */
    gb_runup_cut *cuts;           /* pair-major: cuts[p * n_orders + j] */
    size_t map_pair;              /* the pair whose order maps are kept */
    struct gb_ordermap_result *exp_map, *num_map;  /* owned (gearbench/ordermap_run.h):
                                     the order maps of that pair's bench and model channel */
    int pass;                     /* every judged check-3 metric passed */
    double seconds;               /* wall time */
    struct gb_ordermap_result *campbell_map;  /* owned: the rpm-frequency map of that pair's
                                     bench channel, the Campbell diagram's underlay */
    gb_campbell *campbell;        /* owned: the model's modes over that map's speed range
                                     (the simulation's parameters and laws), the mesh order
                                     lines h Z_w (h = 1..max(3, runup_orders)) and their
                                     crossings (docs/validate.md "Check 3") */
    char campbell_note[512];      /* "" or why there is no diagram (the map or the modes
                                     could not be made from this recording; not judged,
                                     so check 3 goes on): campbell and campbell_map NULL */
} gb_runup_result;

/* The model's worm tape as its own calibration run estimates it (docs/fit.md, "The TE
 * through the calibration"): the numerical bench's worm pulses made through the bench's
 * calibrated stripes, in a simulation of the campaign's calibration run, estimated as
 * the bench's are. NULL: not calibrated (the campaign has no tape_calibration); the
 * model's gear tape stays ideal. */
typedef struct gb_model_tapes {
    double *worm_angles;             /* [worm_ppr] or NULL; numbered as the bench's */
    int worm_ppr;
} gb_model_tapes;

typedef struct gb_validation {
    const gb_campaign *campaign;     /* borrowed: must outlive the validation */
    size_t samples_per_rev, mesh_order;
    gb_te_geometry te_geometry;      /* from the parameters, lead angle from the radii */
    double *tape_angles;             /* [tape_ppr] calibrated worm stripes, or NULL */
    int tape_ppr;
    double *gear_tape_angles;        /* [gear_tape_ppr] calibrated gear stripes, or NULL
                                        (the calibration recording has no gear tach, or
                                        too short a one: gear_tape_note says why) */
    int gear_tape_ppr;
    char gear_tape_note[512];        /* why the gear tape was not calibrated, or "" */
    double calibration_rpm;          /* with tape_calibration: the calibration run's mean worm
                                        speed (its worm tach), rpm */
    double calibration_duration_s;   /* its length, s */
    double calibration_torque_Nm;    /* its /meta torque_Nm, else 0 (unloaded) */
    gb_model_tapes model_tapes;      /* the campaign's model through that run: the tapes its
                                        TE and chain use (worm_angles NULL: ideal tapes) */
    double model_tape_phase;         /* rad: the shaft angle of the calibrated worm tape's
                                        stripe 0 in the model (check 1's TE shift at test
                                        model_tape_test, the nearest the calibration speed) */
    size_t model_tape_test;
    size_t n_tests;
    gb_test_result *tests;           /* campaign order */
    size_t n_series;
    gb_series_result *series;        /* speed series by torque, then torque series by speed */
    gb_finding findings[GB_FINDINGS];
    size_t checks, failed;           /* judged metrics and how many failed */
    int pass;                        /* failed == 0 */
    int jobs;                        /* threads used */
    double seconds_setup, seconds_tests, seconds_checks;   /* wall times */
    size_t n_runups;
    gb_runup_result *runups;         /* campaign->runups order: check 3 */
} gb_validation;

typedef struct gb_validate_options {
    int jobs;                  /* worker threads, 0 = OpenMP's default (all cores) */
    gb_progress_fn progress;   /* fraction of tests done; called from one thread at a
                                  time (inside a critical section); may be NULL */
    void *progress_user;
    int write_report;          /* gb_validate_to_dir (results.h): write report.html (default 1) */
    const char *tool_version;  /* report footer and results.json; NULL: "gearbench " GB_VERSION */
    const char *date;          /* report footer; NULL: left out (reproducible output) */
} gb_validate_options;

GB_API void gb_validate_options_init(gb_validate_options *opt);

/* Run the campaign: check the inputs, calibrate the worm tape when asked, then for
 * every test (in parallel over `jobs` threads, OpenMP) read the bench recording
 * (tach channels and the bench channels of [pairs]), run the chain, simulate the
 * operating point (gb_contributions_simulate: the campaign's parameters with
 * worm_speed_rpm, gear_torque_Nm and sim_duration_s of the test), run the same chain
 * on the simulation, analyse its force contributions, and compute check 1; then the
 * check-2 series and the findings. Results do not depend on the
 * number of threads (bit for bit). NULL on error, with the error of the first failing
 * test in campaign order. */
GB_API gb_validation *gb_validate_run(const gb_campaign *c, const gb_validate_options *opt);
GB_API void gb_validation_destroy(gb_validation *v);   /* NULL is a no-op */


#ifdef __cplusplus
}
#endif
#endif
