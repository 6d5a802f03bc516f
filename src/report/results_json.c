/* results.json (docs/validate.md): every index, TSA and check metric of a validation, with
 * the fixed keys schema_version, tests[i].name, .worm_speed_rpm, .gear_torque_Nm,
 * .check1.te.correlation/.nrmse/.shift_deg and .check2.CHANNEL.index_exp/.index_num,
 * plus the series of check 2, the findings, the tolerances and the settings used.
 * Deterministic: no clock, no thread count, so serial and parallel runs write the
 * same bytes. */
#include "gearbench/results.h"
#include "gearbench/geometry.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/ordermap_run.h"
#include "campbell_figure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A builder that remembers the first allocation failure, so that a long sequence of
 * sets is checked once. */
typedef struct jb {
    int failed;
} jb;

static json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

static void set(jb *b, json_t *obj, const char *key, json_t *val)
{
    if (val == NULL || obj == NULL || gb_json_set(obj, key, val) != 0)
        b->failed = 1;
}

static void push(jb *b, json_t *arr, json_t *val)
{
    if (val == NULL || arr == NULL || json_array_append_new(arr, val) != 0)
        b->failed = 1;
}

static json_t *jstr(const char *s)
{
    return gb_json_text(s != NULL ? s : "");
}

/* 1 / 0 / -1 -> true / false / null */
static json_t *jpass(int p)
{
    return p < 0 ? json_null() : json_boolean(p != 0);
}

static json_t *jdoubles(const double *x, size_t n)
{
    return gb_json_doubles(x, n);
}

static json_t *pulse_json(jb *b, const gb_tach *t)
{
    json_t *o = json_object();
    const gb_pulse_report *r = gb_tach_report(t);
    set(b, o, "edges", json_integer((json_int_t)gb_tach_edge_count(t)));
    set(b, o, "missing", json_integer((json_int_t)r->missing));
    set(b, o, "extra", json_integer((json_int_t)r->extra));
    set(b, o, "first_bad_time_s", jnum(r->first_bad_time));
    set(b, o, "ppr", json_integer(gb_tach_ppr(t)));
    set(b, o, "tape", jstr(gb_tach_stripe_angles(t) ? "corrected" : "ideal"));
    json_t *reps = json_array();
    for (size_t i = 0; i < r->n_repairs; i++) {
        json_t *e = json_object();
        set(b, e, "time_s", jnum(r->repairs[i].time_s));
        set(b, e, "kind", jstr(r->repairs[i].kind == GB_PULSE_INSERTED ? "inserted" : "removed"));
        push(b, reps, e);
    }
    set(b, o, "repairs", reps);
    return o;
}

/* the analysed revolutions' first and last worm tach edges: the chain's, or (a chain
 * that leaves them 0) the edge nearest the grid's start and the one R revolutions on */
static void edge_span(const gb_chain_result *cr, double *first, double *last)
{
    *first = cr->first_edge_s;
    *last = cr->last_edge_s;
    if (cr->last_edge_s > cr->first_edge_s || cr->revolutions == 0)
        return;
    const double *t = gb_tach_edge_times(cr->tach);
    size_t n = gb_tach_edge_count(cr->tach), k0 = 0, P = (size_t)gb_tach_ppr(cr->tach);
    for (size_t k = 1; k < n; k++)
        if (fabs(t[k] - cr->t_query[0]) < fabs(t[k0] - cr->t_query[0]))
            k0 = k;
    *first = n > 0 ? t[k0] : NAN;
    *last = k0 + cr->revolutions * P < n ? t[k0 + cr->revolutions * P] : NAN;
}

static json_t *run_json(jb *b, const gb_validation *v, const gb_run_result *r, int model,
                        const char *recording, int full)
{
    const gb_campaign *c = v->campaign;
    const gb_chain_result *cr = r->chain;
    const size_t S = v->samples_per_rev;
    const size_t max_order = GB_RESULTS_MAX_ORDER < S / 2 - 1 ? GB_RESULTS_MAX_ORDER : S / 2 - 1;
    json_t *o = json_object();
    set(b, o, "recording", recording ? jstr(recording) : json_null());
    set(b, o, "mean_rpm", jnum(cr->mean_rpm));
    set(b, o, "gear_mean_rpm", jnum(r->gear_mean_rpm));
    set(b, o, "revolutions", json_integer((json_int_t)cr->revolutions));
    set(b, o, "te_revolutions", json_integer((json_int_t)r->te_revolutions));
    set(b, o, "theta_start_rad", jnum(cr->theta_start));
    set(b, o, "t_start_s", jnum(cr->t_query[0]));
    double e0, e1;
    edge_span(cr, &e0, &e1);
    set(b, o, "first_edge_s", jnum(e0));
    set(b, o, "last_edge_s", jnum(e1));
    json_t *pulses = json_object();
    set(b, pulses, "worm", pulse_json(b, cr->tach));
    set(b, pulses, "gear", pulse_json(b, r->gear_tach));
    set(b, o, "pulses", pulses);
    json_t *te = json_object();
    set(b, te, "index_m", jnum(r->te_index));
    double ss = 0.0, mean = 0.0;
    for (size_t j = 0; j < S; j++)
        mean += r->te_tsa[j];
    mean /= (double)S;
    for (size_t j = 0; j < S; j++)
        ss += (r->te_tsa[j] - mean) * (r->te_tsa[j] - mean);
    set(b, te, "rms_m", jnum(sqrt(ss / (double)S)));
    if (full) {
        set(b, te, "tsa", jdoubles(r->te_tsa, S));
        set(b, te, "orders", jdoubles(r->te_orders, max_order + 1));
    }
    set(b, o, "te", te);
    json_t *chans = json_object();
    for (size_t k = 0; k < c->n_pairs; k++) {
        const gb_chain_channel *ch = &cr->channels[k];
        json_t *co = json_object();
        set(b, co, "index", jnum(ch->index));
        set(b, co, "mean", jnum(ch->orders[0]));
        if (full) {
            set(b, co, "tsa", jdoubles(ch->tsa, S));
            set(b, co, "orders", jdoubles(ch->orders, max_order + 1));
        }
        set(b, chans, model ? c->pairs[k].model : c->pairs[k].bench, co);
    }
    set(b, o, "channels", chans);
    if (full) {
        json_t *ias = json_object();
        set(b, ias, "time_s", jdoubles(r->ias_t, r->n_ias));
        set(b, ias, "rpm", jdoubles(r->ias_rpm, r->n_ias));
        set(b, o, "ias", ias);
    }
    return o;
}

static json_t *test_json(jb *b, const gb_validation *v, const gb_test_result *t, int full)
{
    const gb_campaign *c = v->campaign;
    const size_t S = v->samples_per_rev;
    json_t *o = json_object();
    set(b, o, "name", jstr(t->test->name));
    set(b, o, "worm_speed_rpm", jnum(t->test->worm_speed_rpm));
    set(b, o, "gear_torque_Nm", jnum(t->test->gear_torque_Nm));
    set(b, o, "pass", json_boolean(t->pass));
    if (t->test->from_line || t->test->to_line) {
        set(b, o, "from_s", jnum(t->test->from_s));
        set(b, o, "to_s", jnum(t->test->to_s));
    }
    json_t *sp = json_object();
    set(b, sp, "declared_rpm", jnum(t->test->worm_speed_rpm));
    set(b, sp, "measured_rpm", jnum(t->measured_rpm));
    set(b, sp, "deviation", jnum(t->measured_rpm / t->test->worm_speed_rpm - 1.0));
    set(b, sp, "tolerance", jnum(GB_SPEED_CHECK_TOLERANCE));
    set(b, sp, "pass", json_boolean(t->speed_pass));
    if (!t->speed_pass)
        set(b, sp, "message", jstr(t->speed_note));
    set(b, o, "speed_check", sp);
    json_t *tc = json_object();
    set(b, tc, "declared_Nm", jnum(t->test->gear_torque_Nm));
    set(b, tc, "recorded_Nm", jnum(t->recorded_torque_Nm));
    set(b, tc, "deviation_Nm", jnum(t->recorded_torque_Nm - t->test->gear_torque_Nm));
    set(b, tc, "tolerance_Nm", jnum(t->torque_tolerance_Nm));
    set(b, tc, "pass", jpass(t->torque_pass));
    if (t->torque_pass == 0)
        set(b, tc, "message", jstr(t->torque_note));
    set(b, o, "torque_check", tc);
    json_t *c1 = json_object(), *te = json_object();
    set(b, te, "correlation", jnum(t->te.correlation));
    set(b, te, "nrmse", jnum(t->te.nrmse));
    set(b, te, "shift_deg", jnum(t->te.shift_deg));
    set(b, te, "shift_samples", json_integer((json_int_t)t->te.shift_samples));
    set(b, te, "correlation_pass", jpass(t->te_correlation_pass));
    set(b, te, "nrmse_pass", jpass(t->te_nrmse_pass));
    set(b, te, "magnitude_ratio", jnum(t->te_magnitude_ratio));
    set(b, te, "magnitude_pass", jpass(t->te_magnitude_pass));
    set(b, te, "index_exp_m", jnum(t->exp.te_index));
    set(b, te, "index_num_m", jnum(t->num.te_index));
    if (full) {
        set(b, te, "exp_normalised", jdoubles(t->te_exp_n, S));
        set(b, te, "num_aligned", jdoubles(t->te_num_n, S));
    }
    set(b, c1, "te", te);
    json_t *c1ch = json_object();
    for (size_t k = 0; k < c->n_pairs; k++) {
        const gb_pair_result *p = &t->pairs[k];
        json_t *po = json_object();
        set(b, po, "model", jstr(c->pairs[k].model));
        set(b, po, "correlation", jnum(p->shape.correlation));
        set(b, po, "nrmse", jnum(p->shape.nrmse));
        set(b, po, "shift_deg", jnum(p->shape.shift_deg));
        set(b, po, "pass", jpass(p->shape_pass));
        if (c->pairs[k].frf != NULL) {
            /* compared through the measured housing path: the units agree */
            set(b, po, "housing", jstr(c->pairs[k].housing));
            set(b, po, "housing_orders", json_integer((json_int_t)p->housing_orders));
            set(b, po, "magnitude_ratio", jnum(p->magnitude_ratio));
            set(b, po, "magnitude_pass", jpass(p->magnitude_pass));
        }
        set(b, c1ch, c->pairs[k].bench, po);
    }
    set(b, c1, "channels", c1ch);
    if (c->line_frequency_hz > 0.0) {
        /* the worm orders on a line harmonic, left out of the channels' check 1 */
        json_t *lo = json_array();
        for (size_t j = 0; j < t->n_line_orders; j++)
            push(b, lo, json_integer((json_int_t)t->line_orders[j]));
        set(b, c1, "line_orders", lo);
    }
    set(b, o, "check1", c1);
    json_t *c2 = json_object();
    for (size_t k = 0; k < c->n_pairs; k++) {
        json_t *po = json_object();
        set(b, po, "model", jstr(c->pairs[k].model));
        set(b, po, "index_exp", jnum(t->pairs[k].index_exp));
        set(b, po, "index_num", jnum(t->pairs[k].index_num));
        set(b, c2, c->pairs[k].bench, po);
    }
    set(b, o, "check2", c2);
    set(b, o, "experiment", run_json(b, v, &t->exp, 0, t->test->recording, full));
    json_t *m = run_json(b, v, &t->num, 1, NULL, full);
    set(b, m, "sim_duration_s", jnum(t->sim_duration_s));
    set(b, m, "contributions", gb_contributions_json(&t->contrib));
    set(b, o, "model", m);
    return o;
}

static json_t *series_json(jb *b, const gb_validation *v, const gb_series_result *s)
{
    const gb_campaign *c = v->campaign;
    json_t *o = json_object();
    int speed = s->kind == GB_SERIES_SPEED;
    set(b, o, "over", jstr(speed ? "speed" : "torque"));
    set(b, o, speed ? "gear_torque_Nm" : "worm_speed_rpm", jnum(s->fixed));
    set(b, o, speed ? "worm_speed_rpm" : "gear_torque_Nm", jdoubles(s->x, s->n));
    json_t *names = json_array();
    for (size_t i = 0; i < s->n; i++)
        push(b, names, jstr(v->tests[s->tests[i]].test->name));
    set(b, o, "tests", names);
    json_t *chans = json_object();
    for (size_t k = 0; k < c->n_pairs; k++) {
        const gb_series_pair *p = &s->pairs[k];
        json_t *po = json_object();
        set(b, po, "model", jstr(c->pairs[k].model));
        set(b, po, "index_exp", jdoubles(p->exp, s->n));
        set(b, po, "index_num", jdoubles(p->num, s->n));
        set(b, po, "exp_normalised", jdoubles(p->exp_n, s->n));
        set(b, po, "num_normalised", jdoubles(p->num_n, s->n));
        set(b, po, "agreement", jnum(p->trend.agreement));
        set(b, po, "max_difference", jnum(p->trend.max_difference));
        set(b, po, "exp_rising", json_boolean(p->trend.exp_rising));
        set(b, po, "num_rising", json_boolean(p->trend.num_rising));
        set(b, po, "agreement_pass", jpass(p->agreement_pass));
        set(b, po, "difference_pass", jpass(p->difference_pass));
        set(b, po, "pass", jpass(p->pass));
        set(b, chans, c->pairs[k].bench, po);
    }
    set(b, o, "channels", chans);
    return o;
}

static const char *verdict_key(gb_finding_verdict v)
{
    return v == GB_FINDING_HOLDS ? "holds" : v == GB_FINDING_FAILS ? "does_not_hold" : "unknown";
}

static json_t *summary_json(jb *b, const gb_validation *v)
{
    json_t *sum = json_object();
    set(b, sum, "pass", json_boolean(v->pass));
    set(b, sum, "checks", json_integer((json_int_t)v->checks));
    set(b, sum, "failed", json_integer((json_int_t)v->failed));
    set(b, sum, "tests", json_integer((json_int_t)v->n_tests));
    size_t tests_failed = 0;
    for (size_t i = 0; i < v->n_tests; i++)
        tests_failed += !v->tests[i].pass;
    set(b, sum, "tests_failed", json_integer((json_int_t)tests_failed));
    set(b, sum, "series", json_integer((json_int_t)v->n_series));
    if (v->n_runups > 0) {   /* only with run-up tests: a steady campaign's file is unchanged */
        size_t rf = 0;
        for (size_t i = 0; i < v->n_runups; i++)
            rf += !v->runups[i].pass;
        set(b, sum, "runup_tests", json_integer((json_int_t)v->n_runups));
        set(b, sum, "runup_tests_failed", json_integer((json_int_t)rf));
    }
    return sum;
}

static json_t *campaign_json(jb *b, const gb_validation *v)
{
    const gb_campaign *c = v->campaign;
    json_t *co = json_object();
    set(b, co, "name", jstr(c->name));
    set(b, co, "file", jstr(c->path));
    set(b, co, "description", jstr(c->description));
    set(b, co, "params", jstr(c->params_path));
    set(b, co, "tach_worm", jstr(c->tach_worm));
    set(b, co, "tach_gear", jstr(c->tach_gear));
    set(b, co, "worm_ppr", c->worm_ppr ? json_integer(c->worm_ppr) : json_null());
    set(b, co, "gear_ppr", c->gear_ppr ? json_integer(c->gear_ppr) : json_null());
    set(b, co, "samples_per_rev", json_integer((json_int_t)v->samples_per_rev));
    set(b, co, "mesh_order", json_integer((json_int_t)v->mesh_order));
    set(b, co, "tape_calibration", c->tape_calibration ? jstr(c->tape_calibration) : json_null());
    set(b, co, "worm_tape", jstr(v->tape_angles ? "calibrated" : "uncorrected"));
    set(b, co, "gear_tape", jstr(v->gear_tape_angles ? "calibrated"
                                  : c->gear_tape_correction ? "corrected" : "uncorrected"));
    if (v->gear_tape_note[0] != '\0')
        set(b, co, "gear_tape_note", jstr(v->gear_tape_note));
    if (v->model_tapes.worm_angles != NULL) {
        /* the model through the same calibration (docs/fit.md, "The TE through the
         * calibration") */
        json_t *mt = json_object();
        set(b, mt, "calibration_rpm", jnum(v->calibration_rpm));
        set(b, mt, "calibration_duration_s", jnum(v->calibration_duration_s));
        set(b, mt, "calibration_torque_Nm", jnum(v->calibration_torque_Nm));
        set(b, mt, "worm_tape_phase_rad", jnum(v->model_tape_phase));
        set(b, mt, "phase_from_test", jstr(c->tests[v->model_tape_test].name));
        set(b, co, "model_worm_tape", mt);
    }
    set(b, co, "gear_tape_correction", json_boolean(c->gear_tape_correction));
    set(b, co, "pulses", jstr(c->pulses == GB_PULSES_REFUSE ? "refuse" : "repair"));
    set(b, co, "sim_duration_s", jnum(isfinite(c->sim_duration_s) ? c->sim_duration_s
                                                                   : c->params.duration_s));
    if (c->n_runups > 0)   /* check 3's settings, with run-up tests only */
        set(b, co, "runup_orders", jdoubles(c->runup_orders, c->n_runup_orders));
    if (c->n_runups > 0 || c->line_frequency_hz > 0.0)   /* checks 1 and 3 use it */
        set(b, co, "line_frequency_hz", jnum(c->line_frequency_hz));
    json_t *pairs = json_array();
    for (size_t k = 0; k < c->n_pairs; k++) {
        json_t *po = json_object();
        set(b, po, "bench", jstr(c->pairs[k].bench));
        set(b, po, "model", jstr(c->pairs[k].model));
        char d[2] = { c->pairs[k].direction, 0 };
        set(b, po, "direction", d[0] ? jstr(d) : json_null());
        set(b, po, "body", c->pairs[k].body == 0 ? jstr("worm") : c->pairs[k].body == 1 ? jstr("gear")
                                                                                       : json_null());
        push(b, pairs, po);
    }
    set(b, co, "pairs", pairs);
    return co;
}

static json_t *tolerances_json(jb *b, const gb_tolerances *t, int runups)
{
    json_t *tol = json_object();
    set(b, tol, "te_correlation_min", jnum(t->te_correlation_min));
    set(b, tol, "te_nrmse_max", jnum(t->te_nrmse_max));
    set(b, tol, "channel_correlation_min", jnum(t->channel_correlation_min));
    set(b, tol, "channel_nrmse_max", jnum(t->channel_nrmse_max));
    set(b, tol, "trend_agreement_min", jnum(t->trend_agreement_min));
    set(b, tol, "normalized_difference_max", jnum(t->normalized_difference_max));
    set(b, tol, "te_magnitude_ratio_max", jnum(t->te_magnitude_ratio_max));
    set(b, tol, "torque_deviation_max", jnum(t->torque_deviation_max));
    set(b, tol, "torque_deviation_floor_Nm", jnum(t->torque_deviation_floor_Nm));
    if (runups) {
        set(b, tol, "runup_correlation_min", jnum(t->runup_correlation_min));
        set(b, tol, "runup_peak_speed_max", jnum(t->runup_peak_speed_max));
        set(b, tol, "runup_peak_ratio_max", jnum(t->runup_peak_ratio_max));
    }
    return tol;
}

/* the TE's definition and the geometry it was computed with */
static json_t *te_json(jb *b, const gb_validation *v)
{
    json_t *te = json_object();
    set(b, te, "equation", jstr("te = cos(phi_n) cos(lambda) R_g (theta_w Z_w / Z_g - theta_g), "
                                 "a least-squares line removed (paper Eq. 22 without its "
                                 "kinematic part)"));
    set(b, te, "sign", jstr("positive when the worm leads the gear: the model's mesh "
                             "compression delta = v . q (docs/tach.md)"));
    set(b, te, "pressure_angle_deg", jnum(v->te_geometry.pressure_angle_rad * 180.0 / M_PI));
    set(b, te, "lead_angle_deg",
        jnum(gb_worm_lead_angle(v->te_geometry.worm_starts, v->te_geometry.gear_teeth,
                                v->te_geometry.worm_radius_m, v->te_geometry.gear_radius_m) *
             180.0 / M_PI));
    set(b, te, "worm_radius_m", jnum(v->te_geometry.worm_radius_m));
    set(b, te, "gear_radius_m", jnum(v->te_geometry.gear_radius_m));
    set(b, te, "worm_starts", json_integer(v->te_geometry.worm_starts));
    set(b, te, "gear_teeth", json_integer(v->te_geometry.gear_teeth));
    return te;
}

/* every model parameter in file units, as gb_params_set would restore it */
static json_t *parameters_json(jb *b, const gb_params *p)
{
    json_t *model = json_object();
    char buf[GB_PATH_MAX + 16];
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        const char *key = gb_params_key_name(i);
        if (gb_params_format(p, key, buf, sizeof buf) == GB_OK)
            set(b, model, key, jstr(buf));
    }
    gb_error_clear();
    return model;
}

static json_t *findings_json(jb *b, const gb_validation *v)
{
    json_t *findings = json_array();
    for (size_t i = 0; i < GB_FINDINGS; i++) {
        const gb_finding *f = &v->findings[i];
        json_t *fo = json_object(), *e = json_object(), *m = json_object();
        set(b, fo, "id", jstr(f->id));
        set(b, fo, "statement", jstr(f->statement));
        set(b, e, "verdict", jstr(verdict_key(f->exp)));
        set(b, e, "detail", jstr(f->exp_detail));
        set(b, m, "verdict", jstr(verdict_key(f->num)));
        set(b, m, "detail", jstr(f->num_detail));
        set(b, fo, "experiment", e);
        set(b, fo, "model", m);
        push(b, findings, fo);
    }
    return findings;
}

/* the run-up's Campbell diagram (docs/validate.md "Check 3"): its map, its order lines,
 * the model's lowest mode and the crossings with the bench's resonance speed beside each
 * (the objects of `campbell --recording --json`); NULL on failure */
static json_t *campbell_json(jb *b, const gb_validation *v, const gb_runup_result *r)
{
    const gb_campbell *cb = r->campbell;
    const gb_ordermap_result *m = r->campbell_map;
    gb_campbell_bench_options bo;
    gb_campbell_bench_options_init(&bo);
    gb_campbell_bench *bench = gbr_campbell_bench_borrow(m, r->test->recording, v->campaign->tach_worm,
                                                         bo.peak_window);
    json_t *x = bench != NULL && gb_campbell_bench_peaks(bench, cb) == GB_OK
                ? gbr_campbell_crossings_json(cb, bench) : NULL;
    json_t *o = json_object(), *lines = json_array(), *modes = json_array();
    set(b, o, "channel", jstr(m->channels[0].name));
    set(b, o, "rpm", jdoubles((double[]){ cb->rpm[0], cb->rpm[cb->n_speeds - 1] }, 2));
    set(b, o, "rpm_step", jnum(m->rpm_step));
    set(b, o, "resolution_hz", jnum(m->fs / (double)m->frame_len));
    set(b, o, "peak_window", jnum(bo.peak_window));
    set(b, o, "torque_Nm", jnum(cb->torque_Nm[0]));
    set(b, o, "torque_varies", json_boolean(cb->torque_varies));
    for (size_t l = 0; l < cb->n_lines; l++) {
        json_t *lo = json_object();
        set(b, lo, "order", jnum(cb->lines[l].order));
        set(b, lo, "harmonic", json_integer(cb->lines[l].harmonic));
        push(b, lines, lo);
    }
    set(b, o, "lines", lines);
    for (size_t j = 0; j < cb->n_modes; j++)
        push(b, modes, jnum(cb->frequency_hz[j]));
    set(b, o, "modes_hz", modes);   /* at the range's first speed */
    set(b, o, "crossings", x);
    gb_campbell_bench_destroy(bench);
    return o;
}

/* check 3 of one run-up test (docs/validate.md "Check 3"); the cuts on the grid with full */
static json_t *runup_json(jb *b, const gb_validation *v, const gb_runup_result *r, int full)
{
    const gb_campaign *c = v->campaign;
    json_t *o = json_object();
    set(b, o, "name", jstr(r->test->name));
    set(b, o, "gear_torque_Nm", jnum(r->test->gear_torque_Nm));
    set(b, o, "pass", json_boolean(r->pass));
    set(b, o, "speed_law", jstr(r->speed_law));
    set(b, o, "speed_law_source", jstr(r->law_from_tach ? "tach" : "campaign"));
    set(b, o, "speed_law_rms_rpm", r->law_from_tach ? jnum(r->law_rms_rpm) : json_null());
    set(b, o, "duration_s", jnum(r->duration_s));
    set(b, o, "experiment_rpm", jdoubles((double[]){ r->exp_min_rpm, r->exp_max_rpm }, 2));
    set(b, o, "model_rpm", jdoubles((double[]){ r->num_min_rpm, r->num_max_rpm }, 2));
    set(b, o, "map_channel", jstr(c->pairs[r->map_pair].bench));
    if (full)
        set(b, o, "rpm", jdoubles(r->rpm, r->n_grid));
    json_t *cuts = json_array();
    for (size_t k = 0; k < r->n_cuts; k++) {
        const gb_runup_cut *cu = &r->cuts[k];
        json_t *co = json_object();
        /* the TE's cut (pair n_pairs) is "te" on both sides */
        set(b, co, "bench", jstr(cu->pair < c->n_pairs ? c->pairs[cu->pair].bench : "te"));
        set(b, co, "model", jstr(cu->pair < c->n_pairs ? c->pairs[cu->pair].model : "te"));
        set(b, co, "multiple", jnum(cu->multiple));
        set(b, co, "order", jnum(cu->order));
        set(b, co, "correlation", jnum(cu->correlation));
        set(b, co, "correlation_pass", jpass(cu->correlation_pass));
        set(b, co, "exp_median", jnum(cu->exp_median));
        set(b, co, "num_median", jnum(cu->num_median));
        set(b, co, "exp_peak_rpm", jnum(cu->exp_peak_rpm));
        set(b, co, "num_peak_rpm", jnum(cu->num_peak_rpm));
        set(b, co, "exp_peak_ratio", jnum(cu->exp_peak_ratio));
        set(b, co, "num_peak_ratio", jnum(cu->num_peak_ratio));
        set(b, co, "peak_speed_difference", jnum(cu->peak_speed_difference));
        set(b, co, "peak_ratio", jnum(cu->peak_ratio));
        set(b, co, "peak_speed_pass", jpass(cu->peak_speed_pass));
        set(b, co, "peak_ratio_pass", jpass(cu->peak_ratio_pass));
        set(b, co, "peak_note", jstr(cu->peak_note));
        set(b, co, "bench_peaks", json_integer((json_int_t)cu->n_exp_peaks));
        set(b, co, "points_used", json_integer((json_int_t)cu->n_used));
        if (full) {
            set(b, co, "exp", jdoubles(cu->exp, r->n_grid));
            set(b, co, "num", jdoubles(cu->num, r->n_grid));
            json_t *ex = json_array();
            for (size_t g = 0; g < r->n_grid; g++)
                push(b, ex, json_boolean(cu->excluded[g]));
            set(b, co, "excluded", ex);
        }
        push(b, cuts, co);
    }
    set(b, o, "cuts", cuts);
    if (r->campbell != NULL && r->campbell_map != NULL)
        set(b, o, "campbell", campbell_json(b, v, r));
    else   /* why there is none (not judged) */
        set(b, o, "campbell", json_pack("{s:o}", "note", gb_json_text(r->campbell_note)));
    return o;
}

json_t *gb_validation_json(const gb_validation *v, int full, const char *tool_version)
{
    if (v == NULL) {
        gb_error_set(GB_EINVAL, "validation json: NULL argument");
        return NULL;
    }
    jb b = { 0 };
    json_t *doc = json_object();
    set(&b, doc, "schema_version", json_integer(GB_RESULTS_SCHEMA_VERSION));
    set(&b, doc, "tool", jstr(tool_version ? tool_version : "gearbench " GB_VERSION));
    set(&b, doc, "summary", summary_json(&b, v));
    set(&b, doc, "campaign", campaign_json(&b, v));
    set(&b, doc, "tolerances", tolerances_json(&b, &v->campaign->tol, v->n_runups > 0));
    set(&b, doc, "transmission_error", te_json(&b, v));
    set(&b, doc, "model_parameters", parameters_json(&b, &v->campaign->params));
    json_t *tests = json_array();
    for (size_t i = 0; i < v->n_tests; i++)
        push(&b, tests, test_json(&b, v, &v->tests[i], full));
    set(&b, doc, "tests", tests);
    json_t *series = json_array();
    for (size_t s = 0; s < v->n_series; s++)
        push(&b, series, series_json(&b, v, &v->series[s]));
    set(&b, doc, "series", series);
    set(&b, doc, "findings", findings_json(&b, v));
    if (v->n_runups > 0) {
        json_t *ru = json_array();
        for (size_t i = 0; i < v->n_runups; i++)
            push(&b, ru, runup_json(&b, v, &v->runups[i], full));
        set(&b, doc, "runup_tests", ru);
    }
    if (b.failed) {
        json_decref(doc);
        gb_error_set(GB_ENOMEM, "out of memory building results.json");
        return NULL;
    }
    return doc;
}
