/* gearbench/results.h — the report layer's writers of results (docs/report.md): a
 * validation's results.json, CSV tables and report.html, the force contributions'
 * JSON/CSV, a sweep's sweep.json, sweep.csv and sweep.html, and gb_validate_to_dir,
 * which runs a campaign and writes its folder. The results themselves are computed in
 * memory by gearbench/validate.h and gearbench/insights.h; the charts and pages are
 * drawn with gearbench/report.h; files are written atomically (gearbench/output.h).
 * Every writer is deterministic: the same results give the same bytes. */
#ifndef GEARBENCH_RESULTS_H
#define GEARBENCH_RESULTS_H

#include "gearbench/api.h"

#include <stddef.h>
#include <jansson.h>

#include "gearbench/fit.h"
#include "gearbench/insights.h"
#include "gearbench/model.h"
#include "gearbench/validate.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- a validation (gearbench/validate.h) --------------------------------------------- */

/* results.json as a JSON document (caller decrefs): schema_version, tool, campaign,
 * tolerances, settings, tests[] (name, worm_speed_rpm, gear_torque_Nm, check1.te
 * {correlation, nrmse, shift_deg, pass...}, check2.BENCH_CHANNEL {index_exp,
 * index_num, ...}, experiment/model {mean_rpm, revolutions, pulses, tsa, orders ...}),
 * series[], findings[], summary. `full` = 0 leaves out the arrays (TSAs, orders, IAS):
 * the summary `gearbench validate --json` prints. NULL when out of memory. */
GB_API json_t *gb_validation_json(const gb_validation *v, int full, const char *tool_version);

/* CSV tables into folder `dir` (each file through gb_atomic_open/commit):
 * tests.csv (one row per test: metrics, indices, pass/fail), check2.csv (one row per
 * series, point and pair), trends.csv (one row per series and pair), te_tsa.csv
 * (angle and the normalised exp/num TE of every test). */
GB_API int gb_validation_write_csv(const gb_validation *v, const char *dir);

/* report.html at `path` (through gb_report_write): summary and verdict, findings,
 * check 1 (TE grid as the paper's Fig. 23, channel TSA overlays), IAS, order spectra,
 * check 2 (Index_TSA bars per direction over speed and torque, normalised
 * comparisons), method notes. tool_version/date go to the footer (may be NULL). */
GB_API int gb_validation_write_report(const gb_validation *v, const char *path, const char *tool_version,
                               const char *date);

/* The whole job: begin DIR, gb_validate_run, results.json, the CSV tables, report.html
 * (unless opt->write_report is 0), commit. Returns GB_OK when every judged check
 * passed, GB_ECHECK (after writing everything) when one failed, another code (and no
 * output) on error. *out (may be NULL) receives the validation (caller destroys) when
 * the outputs were written. */
GB_API int gb_validate_to_dir(const gb_campaign *c, const char *dir, const gb_validate_options *opt,
                       gb_validation **out);

/* ---- force contributions (gearbench/insights.h) -------------------------------------- */

/* The README.md document, exactly: {"gear": {"x": {"mesh": {"mean": m,
 * "harmonics": h}, "viscous": {..}, "friction": {..}}, "y": {..}, "z": {..}},
 * "worm": {..}} (N). NULL when out of memory. */
GB_API json_t *gb_contributions_json(const gb_contributions *c);
/* Write the JSON document (path ending ".json") or a CSV (".csv": header
 * body,direction,contribution,mean_N,harmonics_N,h1_N,h2_N,h3_N, one row per body,
 * direction and contribution) atomically. GB_EINVAL for another extension,
 * GB_ECANTCREAT / GB_EIO. */
GB_API int gb_contributions_write(const gb_contributions *c, const char *path);

/* ---- the Campbell diagram (gearbench/model.h, docs/campbell.md) --------------------- */

/* {"rpm": [speeds], "torque_Nm": [per speed], "depends_on": "torque", "torque_varies":
 * bool, "modes": [{"mode": 1.., "frequency_hz": [per speed], "damping_ratio": [..],
 * "dof": [..]}], "lines": [{"order", "harmonic" (0: an order asked)}], "crossings":
 * [{"order", "harmonic", "mode", "dof", "rpm", "frequency_hz", "damping_ratio",
 * "torque_Nm"}]} (caller decrefs). NULL when out of memory. */
GB_API json_t *gb_campbell_json(const gb_campbell *c);
/* Write the diagram by the path's extension, atomically: ".json" the document above,
 * ".csv" the crossings (header order,harmonic,mode,dof,rpm,frequency_hz,damping_ratio,
 * torque_Nm, one row per crossing in ascending rpm), ".html" a self-contained page
 * (the diagram as SVG: modes solid, order lines dashed, crossings marked; the table of
 * crossings; footer tool_version, NULL: "gearbench VERSION"). GB_EINVAL for another
 * extension, GB_ECANTCREAT / GB_EIO. */
GB_API int gb_campbell_write(const gb_campbell *c, const char *path, const char *tool_version);

/* ---- parameter sweeps (gearbench/insights.h) ----------------------------------------- */

/* sweep.json: {"schema_version": 1, "format": "gearbench-sweep", "grid": {"axes":
 * [{"key": k, "values": ["v1", ...]}], "points": P, "order": "..."}, "shard":
 * {"index": I, "count": N}, "base": {"section.key": "value", ...}, "analysis":
 * {"samples_per_rev": S, "mesh_order": Z}, "points": [{"index": k, "values":
 * {"key": v}, "status": "ok", "mean_rpm", "efficiency", "power_in_W", "power_out_W",
 * "revolutions", "index_tsa": {"bearing_worm_x": .., .., "te": ..}, "bearing_mean":
 * {..}, "contributions": <gb_contributions_json>}, ...]}. A failed point has
 * "status": "error" and "error": message instead of the numbers. Values that parse
 * as numbers are JSON numbers, others strings. A sampled design (docs/uncertainty.md)
 * has no axes and adds "design": {"kind": "lhs"|"saltelli", "samples": n, "seed": s,
 * "factors": [{"key", "dist": "normal:MEAN:SD", ...}]}, its values as exact numbers,
 * and, when the document holds every point of the design, "uncertainty": {"points",
 * "failed", "quantities": {"index_tsa.te": {"unit", "band": {"n", "mean", "sd", "min",
 * "p5", "p50", "p95", "max"}, "sobol": {"used", "S": {factor: S_i}, "ST", "S_lo",
 * "S_hi", "ST_lo", "ST_hi"}}, ...}} (sobol for Saltelli's design only). NULL when out
 * of memory. */
GB_API json_t *gb_sweep_result_json(const gb_sweep_result *r);

/* DIR (created with its parents) gets sweep.json, sweep.csv (one row per point: index,
 * the varied values, status, mean_rpm, efficiency, powers, bearing means and indices,
 * te index, then mean and harmonics of every contribution) and sweep.html (the
 * report below); each file written atomically, one after the other. To publish the
 * three as one set (a reader sees the old set or the new one), write them into
 * gb_output_dir_temp() and commit, as `gearbench sweep` does (output.h).
 * GB_ECANTCREAT / GB_EIO. */
GB_API int gb_sweep_write(const gb_sweep_result *r, const char *dir);
GB_API int gb_sweep_write_json(const gb_sweep_result *r, const char *path);
GB_API int gb_sweep_write_csv(const gb_sweep_result *r, const char *path);
/* sweep.html (src/report/sweep_report.c): for each varied parameter (the others at
 * their first value), per direction, the mean and the harmonics of each contribution
 * vs the parameter (paper Figs. 28-29 for a friction sweep), Index_TSA of the bearing
 * forces per direction, efficiency and TE index vs the parameter, and a table of all
 * points; for a sampled design, the factors, the bands and the Sobol' indices (a table
 * and a bar chart per quantity). Deterministic (no clock). */
GB_API int gb_sweep_report_write(const gb_sweep_result *r, const char *path);

/* ---- a calibration (gearbench/fit.h, docs/fit.md) ----------------------------------- */

/* fit.json: {"schema_version": 1, "format": "gearbench-fit", "tool", "campaign" {name,
 * path, params, tests, pairs}, "parameters": {KEY: {"start", "value", "stderr" (null: not
 * determined), "identifiable", "reason", "calibrated" (what params.ini holds), "lo", "hi",
 * "unit", "transform", "sensitivity"}}, "correlation": {"keys", "matrix"}, "singular_values",
 * "objective" {terms, residuals by term, dof, noise_floor, chi2_start, chi2, reduced_chi2,
 * covariance_scale}, "solver" {method, iterations, converged, status, tolerances},
 * "cost_history", "evaluations": [{kind: f | jacobian | final, param, chi2, seconds}],
 * "noise": [{test, te_m, channels {BENCH: sigma}}], "jobs", "seconds"}. c and opt may be
 * NULL (left out / defaults). NULL when out of memory. */
GB_API json_t *gb_fit_json(const gb_fit_result *r, const gb_campaign *c, const gb_fit_options *opt,
                           const char *tool_version);
/* The calibrated parameter file (every key of r->calibrated, the mesh surface by its
 * absolute path, a comment per free parameter), atomically. source names the start's
 * file in the header comment (may be NULL). GB_ECANTCREAT / GB_EIO. */
GB_API int gb_fit_write_params(const gb_fit_result *r, const char *source, const char *path);
/* fit.html: the verdict, the parameter table, correlations, singular values, the cost
 * history, the TE's check 1 before and after (both may be NULL: left out), the method.
 * Deterministic for the same inputs (the evaluation times are in fit.json only). */
GB_API int gb_fit_write_report(const gb_fit_result *r, const gb_campaign *c, const gb_validation *before,
                               const gb_validation *after, const char *path, const char *tool_version,
                               const char *date);

typedef struct gb_fit_dir_options {
    gb_fit_options fit;        /* the fit's options (its jobs also run the validations) */
    const char *tool_version;  /* NULL: "gearbench " GB_VERSION */
    const char *date;          /* pages' footer; NULL: left out */
} gb_fit_dir_options;
GB_API void gb_fit_dir_options_init(gb_fit_dir_options *o);

/* The whole job: begin DIR (gb_output_dir_begin: fails before any work when DIR cannot
 * be written), gb_fit_run, then DIR/fit.json, DIR/params.ini, DIR/before/ and DIR/after/
 * (gb_validate_to_dir of the campaign with the start and with the calibrated
 * parameters; a check failing there is a result, not an error) and DIR/fit.html,
 * published in one piece. GB_OK, or the error (nothing written). *out (may be NULL)
 * receives the result (caller destroys). */
GB_API int gb_fit_to_dir(const gb_campaign *c, const gb_fit_free *free_params, size_t n_free,
                         const gb_fit_dir_options *opt, const char *dir, gb_fit_result **out);

#ifdef __cplusplus
}
#endif
#endif
