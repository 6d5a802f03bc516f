/* report.html of a validation (docs/validate.md), through the report builder of report.h:
 * the verdict and summary tables, the paper's findings, check 1 (TE overlays per test
 * as in the paper's Fig. 23, channel TSA overlays), IAS, order spectra, check 2
 * (Index_TSA bars per direction over speed and torque as in Figs. 15, 16, 20, the
 * normalised comparisons of Figs. 17, 18, 21, 22) and the method notes. Deterministic:
 * the page depends only on the validation (no clock, no thread count). */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/report.h"
#include "runup_report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* TSA overlays plot at most this many points per series (the small multiples are about
 * 300 px wide: more points add bytes, not detail) */
#define PLOT_POINTS 256
/* orders shown in the spectra */
#define SPECTRUM_ORDERS 20

typedef struct page {
    gb_report *r;
    const gb_validation *v;
    int rc;
} page;

static void keep(page *pg, int rc)
{
    if (pg->rc == GB_OK && rc != GB_OK)
        pg->rc = rc;
}

/* "1200 rpm", "4 N m" style labels, locale-independent */
static void label_speed(double rpm, char *out, size_t n)
{
    char num[32];
    gb_format_number(rpm, 6, num, sizeof num);
    snprintf(out, n, "%s rpm", num);
}

static void label_torque(double nm, char *out, size_t n)
{
    char num[32];
    gb_format_number(nm, 6, num, sizeof num);
    snprintf(out, n, "%s N m", num);
}

static const char *verdict_name(gb_finding_verdict v)
{
    return v == GB_FINDING_HOLDS ? "holds" : v == GB_FINDING_FAILS ? "does not hold" : "cannot tell";
}

/* the report owns the chart from here on, also when something failed before */
static void add_chart(page *pg, gb_chart *ch, const char *caption)
{
    if (ch == NULL) {
        keep(pg, gb_error_code() != GB_OK ? gb_error_code() : GB_ENOMEM);
        return;
    }
    if (pg->rc != GB_OK) {
        gb_chart_destroy(ch);
        return;
    }
    keep(pg, gb_report_add_chart(pg->r, ch, caption));
}

static const char *fmt(double x, int sig, char *buf, size_t n)
{
    return gb_format_number(x, sig, buf, n);
}

static const char *pass_class(int p)
{
    return p < 0 ? "muted" : p ? "pass" : "fail";
}

static const char *pass_text(int p)
{
    return p < 0 ? "not judged" : p ? "pass" : "fail";
}

/* chart building with one failure path */
#define TRY(call)                      \
    do {                               \
        if ((call) != GB_OK) {         \
            gb_chart_destroy(ch);      \
            return NULL;               \
        }                              \
    } while (0)

static gb_chart *new_chart(gb_chart_kind kind, const char *id, const char *title, const char *xl,
                           const char *yl)
{
    gb_chart *ch = gb_chart_create(kind, title, xl, yl);
    if (ch == NULL)
        return NULL;
    if (gb_chart_set_id(ch, id) != GB_OK) {
        gb_chart_destroy(ch);
        return NULL;
    }
    return ch;
}

/* zero-mean unit-peak TSA, shifted by `shift` samples as check 1 aligned it */
static void shape_aligned(const double *x, size_t n, size_t shift, double *out)
{
    double mean = 0.0, peak = 0.0;
    for (size_t i = 0; i < n; i++)
        mean += x[i];
    mean /= (double)n;
    for (size_t i = 0; i < n; i++)
        if (fabs(x[i] - mean) > peak)
            peak = fabs(x[i] - mean);
    for (size_t j = 0; j < n; j++) {
        double a = x[(j + n - shift % n) % n];
        out[j] = peak > 0.0 ? (a - mean) / peak : NAN;
    }
}

/* An overlay of two shapes over one worm revolution (Fig. 23 style). */
static gb_chart *overlay_chart(const char *id, const char *title, const char *subtitle,
                               const double *exp, const double *num, size_t S, double *xbuf,
                               double *ebuf, double *nbuf)
{
    size_t stride = (S + PLOT_POINTS - 1) / PLOT_POINTS, m = 0;
    for (size_t j = 0; j < S; j += stride, m++) {
        xbuf[m] = 360.0 * (double)j / (double)S;
        ebuf[m] = exp[j];
        nbuf[m] = num[j];
    }
    gb_chart *ch = new_chart(GB_CHART_LINE, id, title, "worm angle (deg)", "normalised");
    if (ch == NULL)
        return NULL;
    gb_series_style se = gb_style_experiment(), sn = gb_style_model();
    TRY(gb_chart_add_series(ch, "experiment", xbuf, ebuf, m, &se));
    TRY(gb_chart_add_series(ch, "model", xbuf, nbuf, m, &sn));
    TRY(gb_chart_set_range(ch, GB_AXIS_X, 0.0, 360.0, 90.0));
    TRY(gb_chart_set_range(ch, GB_AXIS_Y, -1.1, 1.1, 0.5));
    TRY(gb_chart_set_subtitle(ch, subtitle));
    return ch;
}

/* Engineering exponent (a multiple of 3) that writes magnitudes up to maxabs as numbers
 * in [0.01, 10): one unit for every small multiple of a grid (0.05 um, not 50 nm in one
 * cell and 0.2 um in the next). */
static int grid_exponent(double maxabs)
{
    if (!(maxabs > 0) || !isfinite(maxabs))
        return 0;
    return (int)floor(floor(log10(maxabs * 100.0) + 1e-12) / 3.0) * 3;
}

/* Engineering exponent of maxabs (numbers in [1, 1000)): the scale of a spectra grid */
static int eng_exponent(double maxabs)
{
    if (!(maxabs > 0) || !isfinite(maxabs))
        return 0;
    return (int)floor(floor(log10(maxabs) + 1e-12) / 3.0) * 3;
}

/* um (urad) for a TE (worm angle) whose largest value is maxabs, unless that needs long
 * labels (below 0.01 or above 1000 of them) */
static int micro_exponent(double maxabs)
{
    return maxabs / 1e-6 >= 0.01 && maxabs / 1e-6 < 1000 ? -6 : grid_exponent(maxabs);
}

/* rad of worm angle per m of TE along the line of action: the TE as the worm's lead
 * over a rigid pair, theta_w - (Z_g / Z_w) theta_g (gb_te_compute's scale inverted) */
static double te_rad_per_m(const gb_te_geometry *g)
{
    const double lambda = gb_te_lead_angle(g);
    return (double)g->gear_teeth /
           ((double)g->worm_starts * cos(g->pressure_angle_rad) * cos(lambda) * g->gear_radius_m);
}

/* The TE TSA in m, each zero-mean, the model shifted as check 1 aligned it, on one axis
 * in units of 10^exp_m m, and the same TE at the worm (rad) on the right. */
static gb_chart *te_physical_chart(const char *id, const char *title, const char *subtitle,
                                   const double *exp, const double *num, size_t S, size_t shift,
                                   double rad_per_m, int exp_m, int exp_rad, double ymax,
                                   double *xbuf, double *ebuf, double *nbuf)
{
    double me = 0.0, mn = 0.0;
    for (size_t j = 0; j < S; j++) {
        me += exp[j];
        mn += num[j];
    }
    me /= (double)S;
    mn /= (double)S;
    size_t stride = (S + PLOT_POINTS - 1) / PLOT_POINTS, m = 0;
    for (size_t j = 0; j < S; j += stride, m++) {
        xbuf[m] = 360.0 * (double)j / (double)S;
        ebuf[m] = exp[j] - me;
        nbuf[m] = num[(j + S - shift % S) % S] - mn;
    }
    gb_chart *ch = new_chart(GB_CHART_LINE, id, title, "worm angle (deg)", "TE");
    if (ch == NULL)
        return NULL;
    gb_series_style se = gb_style_experiment(), sn = gb_style_model();
    TRY(gb_chart_add_series(ch, "experiment", xbuf, ebuf, m, &se));
    TRY(gb_chart_add_series(ch, "model", xbuf, nbuf, m, &sn));
    TRY(gb_chart_set_range(ch, GB_AXIS_X, 0.0, 360.0, 90.0));
    TRY(gb_chart_set_format(ch, GB_AXIS_Y, GB_TICKS_AUTO, "m"));
    TRY(gb_chart_set_exponent(ch, GB_AXIS_Y, exp_m));
    if (ymax > 0.0)
        TRY(gb_chart_set_range(ch, GB_AXIS_Y, -ymax, ymax, 0.0));
    TRY(gb_chart_set_mirror(ch, rad_per_m));
    TRY(gb_chart_set_label(ch, GB_AXIS_Y2, "at the worm"));
    TRY(gb_chart_set_format(ch, GB_AXIS_Y2, GB_TICKS_AUTO, "rad"));
    TRY(gb_chart_set_exponent(ch, GB_AXIS_Y2, exp_rad));
    TRY(gb_chart_set_subtitle(ch, subtitle));
    return ch;
}

/* A channel unit for an axis: as given when the chart takes it (up to 31 bytes), else
 * none (the label then names it). */
static const char *axis_unit(const char *unit)
{
    return unit != NULL && strlen(unit) < 32 ? unit : "";
}

/* tests ordered by torque, then speed: with a full grid each row is one torque */
static void test_order(const gb_validation *v, size_t *order)
{
    size_t n = v->n_tests;
    for (size_t i = 0; i < n; i++)
        order[i] = i;
    for (size_t i = 1; i < n; i++) {
        size_t k = order[i], j = i;
        const gb_campaign_test *t = v->tests[k].test;
        while (j > 0) {
            const gb_campaign_test *u = v->tests[order[j - 1]].test;
            if (u->gear_torque_Nm < t->gear_torque_Nm ||
                (u->gear_torque_Nm == t->gear_torque_Nm && u->worm_speed_rpm <= t->worm_speed_rpm))
                break;
            order[j] = order[j - 1];
            j--;
        }
        order[j] = k;
    }
}

static size_t grid_columns(const gb_validation *v)
{
    double speeds[64];
    size_t n = 0;
    for (size_t i = 0; i < v->n_tests && n < 64; i++) {
        int seen = 0;
        for (size_t j = 0; j < n; j++)
            seen |= speeds[j] == v->tests[i].test->worm_speed_rpm;
        if (!seen)
            speeds[n++] = v->tests[i].test->worm_speed_rpm;
    }
    if (n >= 2 && n <= 6)
        return n;
    return v->n_tests < 3 ? (v->n_tests ? v->n_tests : 1) : 3;
}

static void test_title(const gb_test_result *t, char *out, size_t n)
{
    char s[48], q[48];
    label_speed(t->test->worm_speed_rpm, s, sizeof s);
    label_torque(t->test->gear_torque_Nm, q, sizeof q);
    snprintf(out, n, "%s, %s", s, q);
}

/* The verdict, how the tapes were treated, and what the comparison normalises. */
static void summary_verdict(page *pg)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    char buf[1024];
    if (v->pass)
        snprintf(buf, sizeof buf, "All %zu judged checks are within their tolerances (%zu tests).",
                 v->checks, v->n_tests);
    else
        snprintf(buf, sizeof buf, "%zu of %zu judged checks are outside their tolerances (%zu tests): see the tables below.",
                 v->failed, v->checks, v->n_tests);
    keep(pg, gb_report_note(pg->r, v->pass ? "pass" : "fail", buf));
    if (v->tape_angles == NULL)
        keep(pg, gb_report_note(pg->r, "warn",
                                "The worm tape was left uncorrected (no tape_calibration in the "
                                "campaign): its stripe spacing errors are part of the experimental "
                                "TE. Correcting it over the bench run itself would remove the TE "
                                "too, since the mesh order is a worm order (docs/tach.md)."));
    else {
        if (v->gear_tape_angles != NULL)
            snprintf(buf, sizeof buf, "The tapes' geometry (worm %d, gear %d stripes) was calibrated "
                     "on '%s' and matched to every bench recording (docs/tach.md): both are needed for "
                     "the TE, since the mesh order is a worm order and, as gear order Z_g, a gear "
                     "order too.", v->tape_ppr, v->gear_tape_ppr, c->tape_calibration);
        else
            snprintf(buf, sizeof buf, "The worm tape geometry (%d stripes) was calibrated on '%s' and "
                     "matched to every bench recording (docs/tach.md); the gear tape was taken as "
                     "ideal (%s): its stripe errors at gear order Z_g are part of the "
                     "experimental TE.", v->tape_ppr, c->tape_calibration, v->gear_tape_note);
        keep(pg, gb_report_note(pg->r, "info", buf));
    }
    keep(pg, gb_report_note(pg->r, "info",
                            "Accelerations (bench) and bearing forces (model) are compared after "
                            "normalisation: as in the paper, the housing's frequency response near "
                            "the bearings is assumed flat in the band of the mesh orders, so the "
                            "shapes and trends are comparable but not the magnitudes."));
}

/* The campaign's facts: files, scope, angle domain, tolerances. */
static void summary_facts(page *pg)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    char buf[1024];
    keep(pg, gb_report_fact(pg->r, "Campaign", c->name));
    if (c->description[0])
        keep(pg, gb_report_fact(pg->r, "Description", c->description));
    keep(pg, gb_report_fact(pg->r, "Campaign file", c->path));
    keep(pg, gb_report_fact(pg->r, "Model parameters", c->params_path));
    snprintf(buf, sizeof buf, "%zu tests, %zu channel pairs, %zu check-2 series", v->n_tests,
             c->n_pairs, v->n_series);
    keep(pg, gb_report_fact(pg->r, "Scope", buf));
    snprintf(buf, sizeof buf, "%zu samples per worm revolution, Index_TSA at order %zu, tach '%s' / '%s'",
             v->samples_per_rev, v->mesh_order, c->tach_worm, c->tach_gear);
    keep(pg, gb_report_fact(pg->r, "Angle domain", buf));
    {
        char t1[32], t2[32], t3[32], t4[32], t5[32], t6[32], t7[32];
        snprintf(buf, sizeof buf,
                 "check 1 TE: correlation >= %s, nrmse <= %s, rms within a factor %s; "
                 "check 1 channels: correlation >= %s, "
                 "nrmse <= %s; check 2: trend agreement >= %s, largest normalised difference <= %s",
                 isnan(c->tol.te_correlation_min) ? "-" : fmt(c->tol.te_correlation_min, 3, t1, sizeof t1),
                 isnan(c->tol.te_nrmse_max) ? "-" : fmt(c->tol.te_nrmse_max, 3, t2, sizeof t2),
                 isnan(c->tol.te_magnitude_ratio_max) ? "- (not judged)"
                     : fmt(c->tol.te_magnitude_ratio_max, 3, t7, sizeof t7),
                 isnan(c->tol.channel_correlation_min) ? "- (not judged)"
                     : fmt(c->tol.channel_correlation_min, 3, t3, sizeof t3),
                 isnan(c->tol.channel_nrmse_max) ? "- (not judged)" : fmt(c->tol.channel_nrmse_max, 3, t4, sizeof t4),
                 isnan(c->tol.trend_agreement_min) ? "-" : fmt(c->tol.trend_agreement_min, 3, t5, sizeof t5),
                 isnan(c->tol.normalized_difference_max) ? "-"
                     : fmt(c->tol.normalized_difference_max, 3, t6, sizeof t6));
    }
    keep(pg, gb_report_fact(pg->r, "Tolerances", buf));
}

/* Check 1 per test: TE shape and magnitude, pulses repaired. */
static void summary_check1_table(page *pg)
{
    const gb_validation *v = pg->v;
    static const char *const h1[] = {"Test", "Speed (rpm)", "Torque (N m)", "Mean rpm exp / model",
                                     "Revolutions exp / model", "Pulses repaired worm / gear", "TE correlation",
                                     "TE nrmse", "TE rms exp / model", "TE shift (deg)", "Check 1"};
    keep(pg, gb_report_table_begin(pg->r, "summary-check1", "Check 1 per test: TE shape and "
                                   "magnitude (and the paired channels when their tolerances are set); pulses "
                                   "repaired as missing+extra edges of each tach",
                                   h1, 11));
    for (size_t i = 0; i < v->n_tests && pg->rc == GB_OK; i++) {
        const gb_test_result *t = &v->tests[i];
        char sp[32], tq[32], rpm[64], rev[64], pul[64], co[32], nr[32], sh[32], r1[32], r2[32];
        fmt(t->test->worm_speed_rpm, 6, sp, sizeof sp);
        fmt(t->test->gear_torque_Nm, 6, tq, sizeof tq);
        snprintf(rpm, sizeof rpm, "%s / %s", fmt(t->exp.chain->mean_rpm, 6, r1, sizeof r1),
                 fmt(t->num.chain->mean_rpm, 6, r2, sizeof r2));
        snprintf(rev, sizeof rev, "%zu / %zu", t->exp.chain->revolutions, t->num.chain->revolutions);
        const gb_pulse_report *rw = gb_tach_report(t->exp.chain->tach), *rg = gb_tach_report(t->exp.gear_tach);
        snprintf(pul, sizeof pul, "%zu+%zu / %zu+%zu", rw->missing, rw->extra, rg->missing, rg->extra);
        fmt(t->te.correlation, 4, co, sizeof co);
        fmt(t->te.nrmse, 3, nr, sizeof nr);
        fmt(t->te.shift_deg, 4, sh, sizeof sh);
        char mr[32];
        fmt(t->te_magnitude_ratio, 3, mr, sizeof mr);
        const char *cells[11] = {t->test->name, sp, tq, rpm, rev, pul, co, nr, mr, sh, pass_text(t->pass)};
        const char *cls[11] = {NULL, "num", "num", t->speed_pass ? "num" : "fail", "num",
                               rw->missing + rw->extra + rg->missing + rg->extra ? "warn" : "muted",
                               pass_class(t->te_correlation_pass), pass_class(t->te_nrmse_pass),
                               pass_class(t->te_magnitude_pass), "num", t->pass ? "pass" : "fail"};
        keep(pg, gb_report_table_row(pg->r, cells, cls));
    }
    keep(pg, gb_report_table_end(pg->r));
}

/* A test whose recording is not at its declared speed fails: say so with both numbers. */
static void summary_speed_table(page *pg)
{
    const gb_validation *v = pg->v;
    size_t n_speed_failed = 0;
    for (size_t i = 0; i < v->n_tests; i++)
        n_speed_failed += !v->tests[i].speed_pass;
    if (n_speed_failed > 0 && pg->rc == GB_OK) {
        static const char *const hs[] = {"Test", "Declared speed (rpm)", "Measured speed (rpm)",
                                         "Deviation", "Verdict"};
        keep(pg, gb_report_table_begin(pg->r, "summary-speed", "Tests whose bench recording is not "
                                       "at the declared speed (more than 2 % off the worm tach's "
                                       "mean): the model was run at the declared speed", hs, 5));
        for (size_t i = 0; i < v->n_tests && pg->rc == GB_OK; i++) {
            const gb_test_result *t = &v->tests[i];
            if (t->speed_pass)
                continue;
            char d[32], m[32], dev[32];
            fmt(t->test->worm_speed_rpm, 6, d, sizeof d);
            fmt(t->measured_rpm, 6, m, sizeof m);
            snprintf(dev, sizeof dev, "%+.1f %%", 100.0 * (t->measured_rpm / t->test->worm_speed_rpm - 1.0));
            const char *cells[5] = {t->test->name, d, m, dev, t->speed_note};
            const char *cls[5] = {NULL, "num", "num", "fail", "fail"};
            keep(pg, gb_report_table_row(pg->r, cells, cls));
        }
        keep(pg, gb_report_table_end(pg->r));
    }
}

/* A test whose recording says it was made at another torque fails: both numbers. */
static void summary_torque_table(page *pg)
{
    const gb_validation *v = pg->v;
    size_t n_torque_failed = 0;
    for (size_t i = 0; i < v->n_tests; i++)
        n_torque_failed += v->tests[i].torque_pass == 0;
    if (n_torque_failed > 0 && pg->rc == GB_OK) {
        static const char *const hs[] = {"Test", "Declared torque (N m)", "Recorded torque (N m)",
                                         "Deviation (N m)", "Verdict"};
        keep(pg, gb_report_table_begin(pg->r, "summary-torque", "Tests whose bench recording was "
                                       "made at another torque (its /meta torque_Nm, beyond the "
                                       "campaign's torque tolerance): the model was run at the "
                                       "declared torque", hs, 5));
        for (size_t i = 0; i < v->n_tests && pg->rc == GB_OK; i++) {
            const gb_test_result *t = &v->tests[i];
            if (t->torque_pass != 0)
                continue;
            char d[32], m[32], dev[32];
            fmt(t->test->gear_torque_Nm, 6, d, sizeof d);
            fmt(t->recorded_torque_Nm, 6, m, sizeof m);
            snprintf(dev, sizeof dev, "%+.3g", t->recorded_torque_Nm - t->test->gear_torque_Nm);
            const char *cells[5] = {t->test->name, d, m, dev, t->torque_note};
            const char *cls[5] = {NULL, "num", "num", "fail", "fail"};
            keep(pg, gb_report_table_row(pg->r, cells, cls));
        }
        keep(pg, gb_report_table_end(pg->r));
    }
}

/* Check 2 per series and channel pair. */
static void summary_check2_table(page *pg)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    static const char *const h2[] = {"Series", "Bench channel", "Model channel", "Points",
                                     "Trend agreement", "Largest normalised difference",
                                     "Experiment rises", "Model rises", "Check 2"};
    keep(pg, gb_report_table_begin(pg->r, "summary-check2", "Check 2 per series and channel pair",
                                   h2, 9));
    for (size_t s = 0; s < v->n_series && pg->rc == GB_OK; s++) {
        const gb_series_result *sr = &v->series[s];
        char name[96], fix[48];
        if (sr->kind == GB_SERIES_SPEED) {
            label_torque(sr->fixed, fix, sizeof fix);
            snprintf(name, sizeof name, "over speed at %s", fix);
        } else {
            label_speed(sr->fixed, fix, sizeof fix);
            snprintf(name, sizeof name, "over torque at %s", fix);
        }
        for (size_t k = 0; k < c->n_pairs && pg->rc == GB_OK; k++) {
            const gb_series_pair *sp = &sr->pairs[k];
            char pts[16], ag[32], md[32];
            snprintf(pts, sizeof pts, "%zu", sr->n);
            fmt(sp->trend.agreement, 3, ag, sizeof ag);
            fmt(sp->trend.max_difference, 3, md, sizeof md);
            const char *cells[9] = {name, c->pairs[k].bench, c->pairs[k].model, pts, ag, md,
                                    sp->trend.exp_rising ? "yes" : "no",
                                    sp->trend.num_rising ? "yes" : "no", pass_text(sp->pass)};
            const char *cls[9] = {NULL, NULL, "muted", "num", pass_class(sp->agreement_pass),
                                  pass_class(sp->difference_pass), NULL, NULL, pass_class(sp->pass)};
            keep(pg, gb_report_table_row(pg->r, cells, cls));
        }
    }
    keep(pg, gb_report_table_end(pg->r));
}

static void summary_section(page *pg)
{
    keep(pg, gb_report_section(pg->r, "summary", "Summary"));
    summary_verdict(pg);
    summary_facts(pg);
    summary_check1_table(pg);
    summary_speed_table(pg);
    summary_torque_table(pg);
    summary_check2_table(pg);
}

static void findings_section(page *pg)
{
    const gb_validation *v = pg->v;
    keep(pg, gb_report_section(pg->r, "findings", "Do the paper's findings hold?"));
    keep(pg, gb_report_paragraph(pg->r,
                                 "Each finding of the paper is tested on the experiment (the bench "
                                 "recordings) and on the model (the simulations of the same "
                                 "operating points), with the numbers behind the verdict."));
    static const char *const h[] = {"Finding", "Experiment", "Model"};
    keep(pg, gb_report_table_begin(pg->r, "findings-table", "The paper's findings on this campaign",
                                   h, 3));
    for (size_t i = 0; i < GB_FINDINGS && pg->rc == GB_OK; i++) {
        const gb_finding *f = &v->findings[i];
        const char *cells[3] = {f->statement, verdict_name(f->exp),
                                verdict_name(f->num)};
        const char *ce = f->exp == GB_FINDING_HOLDS ? "pass" : f->exp == GB_FINDING_FAILS ? "fail" : "warn";
        const char *cm = f->num == GB_FINDING_HOLDS ? "pass" : f->num == GB_FINDING_FAILS ? "fail" : "warn";
        const char *cls[3] = {NULL, ce, cm};
        keep(pg, gb_report_table_row(pg->r, cells, cls));
    }
    keep(pg, gb_report_table_end(pg->r));
    for (size_t i = 0; i < GB_FINDINGS && pg->rc == GB_OK; i++) {
        const gb_finding *f = &v->findings[i];
        char buf[2300];
        keep(pg, gb_report_subsection(pg->r, NULL, f->statement));
        snprintf(buf, sizeof buf, "Experiment (%s): %s.", verdict_name(f->exp), f->exp_detail);
        keep(pg, gb_report_paragraph(pg->r, buf));
        snprintf(buf, sizeof buf, "Model (%s): %s.", verdict_name(f->num), f->num_detail);
        keep(pg, gb_report_paragraph(pg->r, buf));
    }
    keep(pg, gb_report_paragraph(pg->r,
                                 "On friction (docs/model.md): with friction.normal_force = total "
                                 "(elastic plus viscous normal force) the friction force barely "
                                 "fluctuates and y stays the largest direction, as the paper reports; "
                                 "with 'elastic' (the paper's printed f_f = mu K_f q) the fluctuation "
                                 "of the elastic part is carried into x, which can then become the "
                                 "largest. Friction never acts in z: the sliding direction has no z "
                                 "component."));
}

/* The grids of check 1: their cells and the scratch arrays of the overlays. */
typedef struct grid_cells {
    size_t cols;
    int cw, chh;                      /* cell width and height (pixels) */
    double *xb, *eb, *nb, *s1, *s2;   /* [S] each */
} grid_cells;

/* The TE TSA of every test, normalised, experiment vs model (Fig. 23). */
static void te_shape_grid(page *pg, const size_t *order, const grid_cells *g)
{
    const gb_validation *v = pg->v;
    const size_t S = v->samples_per_rev;
    char id[64], title[128], sub[160], a[32], b[32], d[32];
    keep(pg, gb_report_grid_begin(pg->r, "grid-te", g->cols, g->cw, g->chh,
                                  "Transmission error TSA per test, experiment vs model (Fig. 23)"));
    for (size_t o = 0; o < v->n_tests && pg->rc == GB_OK; o++) {
        size_t i = order[o];
        const gb_test_result *t = &v->tests[i];
        snprintf(id, sizeof id, "te-%zu", i);
        test_title(t, title, sizeof title);
        snprintf(sub, sizeof sub, "%s: r = %s, nrmse %s, shift %s deg", t->test->name,
                 fmt(t->te.correlation, 3, a, sizeof a), fmt(t->te.nrmse, 2, b, sizeof b),
                 fmt(t->te.shift_deg, 4, d, sizeof d));
        add_chart(pg, overlay_chart(id, title, sub, t->te_exp_n, t->te_num_n, S, g->xb, g->eb, g->nb), NULL);
    }
    keep(pg, gb_report_grid_end(pg->r));
}

/* The same TSAs in physical units, one range for the whole grid. */
static void te_physical_grid(page *pg, const size_t *order, const grid_cells *g)
{
    const gb_validation *v = pg->v;
    const size_t S = v->samples_per_rev;
    char id[64], title[128], sub[160], a[32], b[32];
    double f = te_rad_per_m(&v->te_geometry), peak = 0.0;
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_test_result *t = &v->tests[i];
        double me = 0.0, mn = 0.0;
        for (size_t j = 0; j < S; j++) {
            me += t->exp.te_tsa[j];
            mn += t->num.te_tsa[j];
        }
        me /= (double)S;
        mn /= (double)S;
        for (size_t j = 0; j < S; j++)
            peak = fmax(peak, fmax(fabs(t->exp.te_tsa[j] - me), fabs(t->num.te_tsa[j] - mn)));
    }
    /* um and urad, unless the TE is so small or large that they would need long labels */
    int em = micro_exponent(peak), er = micro_exponent(peak * f);
    /* one range for the grid (the largest |TE| and 8 %), so the magnitudes compare across
     * tests at a glance */
    double ymax = isfinite(peak) ? 1.08 * peak : 0.0;
    char fu[32], gcap[512];
    snprintf(gcap, sizeof gcap, "The same TSAs in physical units, each zero-mean, the model aligned: "
             "the TE along the line of action (left axis) and at the worm, as the worm's angular "
             "lead over a rigid pair (right axis; %s \xC2\xB5rad per \xC2\xB5m, see Method)",
             fmt(f, 4, fu, sizeof fu) /* 1 um x f rad/m = f urad */);
    keep(pg, gb_report_grid_begin(pg->r, "grid-te-phys", g->cols, g->cw, g->chh, gcap));
    for (size_t o = 0; o < v->n_tests && pg->rc == GB_OK; o++) {
        size_t i = order[o];
        const gb_test_result *t = &v->tests[i];
        double lo_e = INFINITY, hi_e = -INFINITY, lo_n = INFINITY, hi_n = -INFINITY;
        for (size_t j = 0; j < S; j++) {
            lo_e = fmin(lo_e, t->exp.te_tsa[j]);
            hi_e = fmax(hi_e, t->exp.te_tsa[j]);
            lo_n = fmin(lo_n, t->num.te_tsa[j]);
            hi_n = fmax(hi_n, t->num.te_tsa[j]);
        }
        snprintf(id, sizeof id, "te-phys-%zu", i);
        test_title(t, title, sizeof title);
        snprintf(sub, sizeof sub, "%s: peak-to-peak %s / %s \xC2\xB5m", t->test->name,
                 fmt((hi_e - lo_e) * 1e6, 3, a, sizeof a), fmt((hi_n - lo_n) * 1e6, 3, b, sizeof b));
        add_chart(pg, te_physical_chart(id, title, sub, t->exp.te_tsa, t->num.te_tsa, S,
                                        t->te.shift_samples, f, em, er, ymax,
                                        g->xb, g->eb, g->nb), NULL);
    }
    keep(pg, gb_report_grid_end(pg->r));
}

/* One grid per channel pair: the TSAs, each zero-mean with unit peak, aligned. */
static void channel_grids(page *pg, const size_t *order, const grid_cells *g)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    const size_t S = v->samples_per_rev;
    char id[64], title[128], sub[160], a[32], b[32];
    for (size_t k = 0; k < c->n_pairs && pg->rc == GB_OK; k++) {
        char cap[256];
        snprintf(cap, sizeof cap, "TSA of %s (experiment) vs %s (model), each zero-mean with unit peak, "
                 "aligned", c->pairs[k].bench, c->pairs[k].model);
        snprintf(title, sizeof title, "%s vs %s", c->pairs[k].bench, c->pairs[k].model);
        snprintf(id, sizeof id, "grid-tsa-%zu", k);
        keep(pg, gb_report_subsection(pg->r, NULL, title));
        keep(pg, gb_report_grid_begin(pg->r, id, g->cols, g->cw, g->chh, cap));
        for (size_t o = 0; o < v->n_tests && pg->rc == GB_OK; o++) {
            size_t i = order[o];
            const gb_test_result *t = &v->tests[i];
            const gb_pair_result *p = &t->pairs[k];
            shape_aligned(t->exp.chain->channels[k].tsa, S, 0, g->s1);
            shape_aligned(t->num.chain->channels[k].tsa, S, p->shape.shift_samples, g->s2);
            snprintf(id, sizeof id, "tsa-%zu-%zu", k, i);
            test_title(t, title, sizeof title);
            snprintf(sub, sizeof sub, "%s: r = %s, nrmse %s", c->pairs[k].bench,
                     fmt(p->shape.correlation, 3, a, sizeof a), fmt(p->shape.nrmse, 2, b, sizeof b));
            add_chart(pg, overlay_chart(id, title, sub, g->s1, g->s2, S, g->xb, g->eb, g->nb), NULL);
        }
        keep(pg, gb_report_grid_end(pg->r));
    }
}

static void check1_section(page *pg, const size_t *order, size_t cols, double *xb, double *eb,
                           double *nb, double *s1, double *s2)
{
    int cw = (int)(960 / cols), chh = cw * 3 / 4;
    if (cw < 240) {
        cw = 240;
        chh = 180;
    }
    keep(pg, gb_report_section(pg->r, "check1", "Check 1: TSA shapes in the angle domain"));
    keep(pg, gb_report_paragraph(pg->r,
                                 "The transmission error of each test, from the two encoders of the "
                                 "bench and of the numerical bench through the same chain (paper "
                                 "Eq. 22, kinematic part and a linear trend removed), averaged over "
                                 "worm revolutions. Each TSA is made zero-mean with unit peak; the "
                                 "model is shifted circularly to the best correlation (the tapes' "
                                 "zero angles are arbitrary). Experiment solid black, model dotted "
                                 "grey, as in the paper's Fig. 23."));
    const grid_cells g = { .cols = cols, .cw = cw, .chh = chh, .xb = xb, .eb = eb, .nb = nb,
                           .s1 = s1, .s2 = s2 };
    te_shape_grid(pg, order, &g);
    /* the same TSAs in physical units: one um (or nm) axis for the whole grid */
    te_physical_grid(pg, order, &g);
    channel_grids(pg, order, &g);
}

static void ias_section(page *pg, const size_t *order, size_t cols)
{
    const gb_validation *v = pg->v;
    char id[64], title[128], sub[160], a[32], b[32];
    int cw = (int)(960 / cols), chh = cw * 3 / 4;
    if (cw < 240) {
        cw = 240;
        chh = 180;
    }
    keep(pg, gb_report_section(pg->r, "ias", "Instantaneous angular speed"));
    keep(pg, gb_report_paragraph(pg->r,
                                 "Elapsed-time IAS of the worm at every tape interval, bench and "
                                 "model. A bench whose motor control lets the speed wander shows it "
                                 "here; the model turns the motor at a constant speed."));
    keep(pg, gb_report_grid_begin(pg->r, "grid-ias", cols, cw, chh, "Worm IAS per test"));
    for (size_t o = 0; o < v->n_tests && pg->rc == GB_OK; o++) {
        size_t i = order[o];
        const gb_test_result *t = &v->tests[i];
        snprintf(id, sizeof id, "ias-%zu", i);
        test_title(t, title, sizeof title);
        snprintf(sub, sizeof sub, "%s: mean %s rpm (model %s)", t->test->name,
                 fmt(t->exp.chain->mean_rpm, 6, a, sizeof a), fmt(t->num.chain->mean_rpm, 6, b, sizeof b));
        gb_chart *ch = new_chart(GB_CHART_LINE, id, title, "time", "worm speed");
        if (ch != NULL) {
            gb_series_style se = gb_style_experiment(), sn = gb_style_model();
            /* units through the axes, so that a scale or offset joins them in the title */
            if (gb_chart_set_format(ch, GB_AXIS_X, GB_TICKS_AUTO, "s") != GB_OK ||
                gb_chart_set_format(ch, GB_AXIS_Y, GB_TICKS_AUTO, "rpm") != GB_OK ||
                gb_chart_add_series(ch, "experiment", t->exp.ias_t, t->exp.ias_rpm, t->exp.n_ias, &se) != GB_OK ||
                gb_chart_add_series(ch, "model", t->num.ias_t, t->num.ias_rpm, t->num.n_ias, &sn) != GB_OK ||
                gb_chart_set_subtitle(ch, sub) != GB_OK) {
                gb_chart_destroy(ch);
                ch = NULL;
            }
        }
        add_chart(pg, ch, NULL);
    }
    keep(pg, gb_report_grid_end(pg->r));
}

/* Stems of orders 1..K of two spectra at the integer worm orders (the chart sets the two
 * series side by side). Linear: amplitudes in the channels' units, one axis when the
 * units agree (the TE), else the model on the right axis; db: 20 log10(A / 1 unit), a
 * 60 dB window under each spectrum's largest order. */
static gb_chart *spectrum_chart(const char *id, const char *title, const char *sub,
                                const double *oe, const double *on, size_t K, const char *ue,
                                const char *un, const char *what, int db, int ee, int en)
{
    double x[SPECTRUM_ORDERS], y1[SPECTRUM_ORDERS], y2[SPECTRUM_ORDERS];
    double me = -INFINITY, mn = -INFINITY;
    int same = strcmp(ue, un) == 0;
    for (size_t k = 1; k <= K; k++) {
        x[k - 1] = (double)k;
        y1[k - 1] = db ? (oe[k] > 0.0 ? 20.0 * log10(oe[k]) : NAN) : oe[k];
        y2[k - 1] = db ? (on[k] > 0.0 ? 20.0 * log10(on[k]) : NAN) : on[k];
        if (isfinite(y1[k - 1]))
            me = fmax(me, y1[k - 1]);
        if (isfinite(y2[k - 1]))
            mn = fmax(mn, y2[k - 1]);
    }
    char yl[96], yr[96], pe[48], pn[48];
    gb_chart *ch = NULL;
    if (db) {
        gb_format_unit(ue, pe, sizeof pe);
        gb_format_unit(un, pn, sizeof pn);
        if (same)
            snprintf(yl, sizeof yl, "%s (dB re 1 %s)", what, pe[0] ? pe : "unit");
        else
            snprintf(yl, sizeof yl, "bench (dB re 1 %s)", pe[0] ? pe : "unit");
        snprintf(yr, sizeof yr, "model (dB re 1 %s)", pn[0] ? pn : "unit");
    } else {
        snprintf(yl, sizeof yl, "%s", same ? what : "bench");
        snprintf(yr, sizeof yr, "model");
    }
    ch = new_chart(GB_CHART_STEMS, id, title, "worm order", yl);
    if (ch == NULL)
        return NULL;
    gb_series_style se = gb_style_experiment(), sn = gb_style_model();
    se.marker = GB_MARKER_CIRCLE;
    sn.marker = GB_MARKER_SQUARE;
    sn.dash = GB_DASH_SOLID;
    sn.y2 = !same;
    TRY(gb_chart_add_series(ch, "experiment", x, y1, K, &se));
    TRY(gb_chart_add_series(ch, "model", x, y2, K, &sn));
    TRY(gb_chart_set_range(ch, GB_AXIS_X, 0.0, (double)K + 1.0, K > 10 ? 5.0 : 1.0));
    if (!same)
        TRY(gb_chart_set_label(ch, GB_AXIS_Y2, yr));
    if (db) {
        /* the next multiple of 20 dB at least 2 dB above the largest order (its marker
         * stays inside), a 60 dB window, stems from the bottom */
        double te = isfinite(me) ? 20.0 * ceil((me + 2.0) / 20.0) : 0.0;
        double tn = isfinite(mn) ? 20.0 * ceil((mn + 2.0) / 20.0) : 0.0;
        if (same)
            te = tn = fmax(te, tn);
        TRY(gb_chart_set_range(ch, GB_AXIS_Y, te - 60.0, te, 20.0));
        if (!same)
            TRY(gb_chart_set_range(ch, GB_AXIS_Y2, tn - 60.0, tn, 20.0));
        TRY(gb_chart_set_baseline(ch, -INFINITY));
    } else {
        TRY(gb_chart_set_format(ch, GB_AXIS_Y, GB_TICKS_AUTO, axis_unit(ue)));
        TRY(gb_chart_set_exponent(ch, GB_AXIS_Y, ee));
        if (!same) {
            TRY(gb_chart_set_format(ch, GB_AXIS_Y2, GB_TICKS_AUTO, axis_unit(un)));
            TRY(gb_chart_set_exponent(ch, GB_AXIS_Y2, en));
        }
    }
    TRY(gb_chart_set_subtitle(ch, sub));
    return ch;
}

static void orders_section(page *pg, const size_t *order, size_t cols)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    const gb_te_geometry *g = &v->te_geometry;
    int db = c->spectra_db;
    size_t K = v->samples_per_rev / 2 - 1;
    if (K > SPECTRUM_ORDERS)
        K = SPECTRUM_ORDERS;
    char id[64], title[128], sub[160], cap[640], ratio[32];
    int cw = (int)(960 / cols), chh = cw * 3 / 4;
    if (cw < 240) {
        cw = 240;
        chh = 180;
    }
    keep(pg, gb_report_section(pg->r, "orders", "Order spectra of the TSAs"));
    fmt((double)g->gear_teeth / (double)g->worm_starts, 6, ratio, sizeof ratio);
    snprintf(cap, sizeof cap, "Orders 1 to %zu of each TSA (single-sided peak amplitudes) %s, "
             "experiment left and model right of each order; the mesh order is worm order %zu. "
             "The TSAs are averaged over worm revolutions, so their orders are whole worm orders; "
             "worm order k is gear order k Z_g/Z_w = %s k (the mesh order is gear order %d), "
             "which is fractional when Z_w does not divide Z_g. Campaign key [report] spectra = "
             "linear | db (docs/validate.md).", K,
             db ? "in dB re 1 of each channel's unit (20 log10 of the amplitude in that unit), a 60 dB window under the largest order"
                : "in the channels' units: the TE in m, the bench channel on the left axis and "
                  "the model channel on the right",
             v->mesh_order, ratio, g->gear_teeth);
    keep(pg, gb_report_paragraph(pg->r, cap));
    /* one scale per grid and axis: the largest order of any test */
    double pe = 0.0, pn = 0.0;
    for (size_t i = 0; i < v->n_tests; i++)
        for (size_t k = 1; k <= K; k++)
            pe = fmax(pe, fmax(v->tests[i].exp.te_orders[k], v->tests[i].num.te_orders[k]));
    int ee = micro_exponent(pe), en;
    keep(pg, gb_report_grid_begin(pg->r, "grid-orders-te", cols, cw, chh, "Transmission error orders"));
    for (size_t o = 0; o < v->n_tests && pg->rc == GB_OK; o++) {
        size_t i = order[o];
        const gb_test_result *t = &v->tests[i];
        snprintf(id, sizeof id, "orders-te-%zu", i);
        test_title(t, title, sizeof title);
        snprintf(sub, sizeof sub, "%s: TE", t->test->name);
        add_chart(pg, spectrum_chart(id, title, sub, t->exp.te_orders, t->num.te_orders, K, "m", "m",
                                     "TE", db, ee, ee), NULL);
    }
    keep(pg, gb_report_grid_end(pg->r));
    for (size_t k = 0; k < c->n_pairs && pg->rc == GB_OK; k++) {
        snprintf(cap, sizeof cap, "Orders of %s (experiment) and %s (model)", c->pairs[k].bench,
                 c->pairs[k].model);
        snprintf(id, sizeof id, "grid-orders-%zu", k);
        pe = pn = 0.0;
        for (size_t i = 0; i < v->n_tests; i++)
            for (size_t o = 1; o <= K; o++) {
                pe = fmax(pe, v->tests[i].exp.chain->channels[k].orders[o]);
                pn = fmax(pn, v->tests[i].num.chain->channels[k].orders[o]);
            }
        ee = eng_exponent(pe);
        en = eng_exponent(pn);
        keep(pg, gb_report_grid_begin(pg->r, id, cols, cw, chh, cap));
        for (size_t o = 0; o < v->n_tests && pg->rc == GB_OK; o++) {
            size_t i = order[o];
            const gb_test_result *t = &v->tests[i];
            snprintf(id, sizeof id, "orders-%zu-%zu", k, i);
            test_title(t, title, sizeof title);
            snprintf(sub, sizeof sub, "%s: %s", t->test->name, c->pairs[k].bench);
            add_chart(pg, spectrum_chart(id, title, sub, t->exp.chain->channels[k].orders,
                                         t->num.chain->channels[k].orders, K,
                                         t->exp.chain->channels[k].unit, t->num.chain->channels[k].unit,
                                         c->pairs[k].bench, db, ee, en), NULL);
        }
        keep(pg, gb_report_grid_end(pg->r));
    }
}

static void series_label(const gb_series_result *sr, char *out, size_t n)
{
    char fix[48];
    if (sr->kind == GB_SERIES_SPEED) {
        label_torque(sr->fixed, fix, sizeof fix);
        snprintf(out, n, "over speed at %s", fix);
    } else {
        label_speed(sr->fixed, fix, sizeof fix);
        snprintf(out, n, "over torque at %s", fix);
    }
}

/* The bar chart of pair k in series s: both indices in their channels' own units over
 * the series' categories. */
static void index_bars_chart(page *pg, size_t s, size_t k, const char *const *cats, size_t ncat)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    const gb_series_result *sr = &v->series[s];
    char id[64], sub[160], a[32], b[32];
    const gb_series_pair *sp = &sr->pairs[k];
    snprintf(id, sizeof id, "bars-%zu-%zu", s, k);
    snprintf(sub, sizeof sub, "agreement %s, largest difference %s",
             fmt(sp->trend.agreement, 3, a, sizeof a), fmt(sp->trend.max_difference, 2, b, sizeof b));
    /* the axes in the channels' own units (m/s^2 on the bench, N in the model) */
    const gb_test_result *t0 = &v->tests[sr->tests[0]];
    const char *ue = t0->exp.chain->channels[k].unit, *un = t0->num.chain->channels[k].unit;
    gb_chart *ch = new_chart(GB_CHART_BARS, id, c->pairs[k].bench, NULL, "experiment");
    if (ch != NULL) {
        gb_series_style se = gb_style_palette(0), sn = gb_style_palette(1);
        sn.y2 = 1;
        char nname[80];
        snprintf(nname, sizeof nname, "model, %s", c->pairs[k].model);
        if (gb_chart_set_categories(ch, cats, ncat) != GB_OK ||
            gb_chart_add_series(ch, "experiment", NULL, sp->exp, ncat, &se) != GB_OK ||
            gb_chart_add_series(ch, nname, NULL, sp->num, ncat, &sn) != GB_OK ||
            gb_chart_set_label(ch, GB_AXIS_Y2, "model") != GB_OK ||
            gb_chart_set_format(ch, GB_AXIS_Y, GB_TICKS_AUTO, axis_unit(ue)) != GB_OK ||
            gb_chart_set_format(ch, GB_AXIS_Y2, GB_TICKS_AUTO, axis_unit(un)) != GB_OK ||
            gb_chart_set_subtitle(ch, sub) != GB_OK) {
            gb_chart_destroy(ch);
            ch = NULL;
        }
    }
    add_chart(pg, ch, NULL);
}

/* Series s's grid of bar charts, one per channel pair (paper Figs. 15, 16 or 20). */
static void index_bars_grid(page *pg, size_t s, const char *lab)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    const gb_series_result *sr = &v->series[s];
    const int speed = sr->kind == GB_SERIES_SPEED;
    char id[64], cap[256];
    /* categories: the speeds or torques of the series */
    char catbuf[64][48];
    const char *cats[64];
    size_t ncat = sr->n < 64 ? sr->n : 64;
    for (size_t i = 0; i < ncat; i++) {
        if (speed)
            label_speed(sr->x[i], catbuf[i], sizeof catbuf[i]);
        else
            label_torque(sr->x[i], catbuf[i], sizeof catbuf[i]);
        cats[i] = catbuf[i];
    }
    snprintf(cap, sizeof cap, "Index_TSA per channel pair %s (%s)", lab,
             speed ? "paper Figs. 15, 16" : "paper Fig. 20");
    snprintf(id, sizeof id, "grid-bars-%zu", s);
    keep(pg, gb_report_grid_begin(pg->r, id, 3, 320, 240, cap));
    for (size_t k = 0; k < c->n_pairs && pg->rc == GB_OK; k++)
        index_bars_chart(pg, s, k, cats, ncat);
    keep(pg, gb_report_grid_end(pg->r));
}

/* The normalised comparison of series s in direction d (0..2: x, y, z; 3: the pairs
 * without a direction), every pair of that direction; nothing when it has none. */
static void normalised_chart(page *pg, size_t s, int d)
{
    static const char dirs[3] = {'x', 'y', 'z'};
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    const gb_series_result *sr = &v->series[s];
    const int speed = sr->kind == GB_SERIES_SPEED;
    char id[64], title[160];
    int any = 0;
    for (size_t k = 0; k < c->n_pairs; k++)
        any |= d < 3 ? c->pairs[k].direction == dirs[d] : c->pairs[k].direction == 0;
    if (!any)
        return;
    snprintf(id, sizeof id, "norm-%zu-%c", s, d < 3 ? dirs[d] : 'o');
    if (d < 3)
        snprintf(title, sizeof title, "%c direction", dirs[d]);
    else
        snprintf(title, sizeof title, "other channels");
    gb_chart *ch = new_chart(GB_CHART_LINE, id, title, speed ? "worm speed" : "gear torque",
                             "normalised Index_TSA");
    if (ch != NULL && gb_chart_set_format(ch, GB_AXIS_X, GB_TICKS_AUTO, speed ? "rpm" : "N m") != GB_OK) {
        gb_chart_destroy(ch);
        ch = NULL;
    }
    size_t color = 0;
    for (size_t k = 0; k < c->n_pairs && ch != NULL; k++) {
        if (d < 3 ? c->pairs[k].direction != dirs[d] : c->pairs[k].direction != 0)
            continue;
        const gb_series_pair *sp = &sr->pairs[k];
        gb_series_style se = gb_style_palette(color), sn = gb_style_palette(color);
        color++;
        se.marker = GB_MARKER_CIRCLE;
        sn.marker = GB_MARKER_SQUARE;
        sn.dash = GB_DASH_DASHED;
        if (gb_chart_add_series(ch, c->pairs[k].bench, sr->x, sp->exp_n, sr->n, &se) != GB_OK ||
            gb_chart_add_series(ch, c->pairs[k].model, sr->x, sp->num_n, sr->n, &sn) != GB_OK) {
            gb_chart_destroy(ch);
            ch = NULL;
        }
    }
    if (ch != NULL && gb_chart_set_range(ch, GB_AXIS_Y, 0.0, 1.05, 0.25) != GB_OK) {
        gb_chart_destroy(ch);
        ch = NULL;
    }
    add_chart(pg, ch, NULL);
}

/* Series s's normalised comparison: one chart per direction, the pairs without one last. */
static void normalised_grid(page *pg, size_t s, const char *lab)
{
    const int speed = pg->v->series[s].kind == GB_SERIES_SPEED;
    char id[64], cap[256];
    snprintf(cap, sizeof cap, "Normalised Index_TSA %s, experiment solid, model dashed (%s)", lab,
             speed ? "paper Figs. 17, 18" : "paper Figs. 21, 22");
    snprintf(id, sizeof id, "grid-norm-%zu", s);
    keep(pg, gb_report_grid_begin(pg->r, id, 3, 320, 240, cap));
    for (int d = 0; d < 4 && pg->rc == GB_OK; d++)
        normalised_chart(pg, s, d);
    keep(pg, gb_report_grid_end(pg->r));
}

static void check2_section(page *pg)
{
    const gb_validation *v = pg->v;
    char id[64], title[160], lab[96];
    keep(pg, gb_report_section(pg->r, "check2", "Check 2: Index_TSA over speed and torque"));
    keep(pg, gb_report_paragraph(pg->r,
                                 "Index_TSA is the amplitude of the first mesh order of each TSA. For "
                                 "every torque tested at several speeds (paper Figs. 15, 16) and every "
                                 "speed tested at several torques (Fig. 20), the bars show the "
                                 "experimental index (left axis, in the bench channel's unit, e.g. "
                                 "m/s\xC2\xB2) and the model's (right axis, in the model channel's "
                                 "unit, N for a bearing force); the line charts show both normalised by "
                                 "the maximum of their series (Figs. 17, 18, 21, 22), which is what "
                                 "the trend agreement and the normalised difference compare."));
    if (v->n_series == 0)
        keep(pg, gb_report_note(pg->r, "warn", "No torque was tested at two speeds and no speed at "
                                "two torques: check 2 has no series."));
    for (size_t s = 0; s < v->n_series && pg->rc == GB_OK; s++) {
        const gb_series_result *sr = &v->series[s];
        series_label(sr, lab, sizeof lab);
        snprintf(id, sizeof id, "series-%zu", s);
        snprintf(title, sizeof title, "Index_TSA %s", lab);
        keep(pg, gb_report_subsection(pg->r, id, title));
        index_bars_grid(pg, s, lab);
        normalised_grid(pg, s, lab);
    }
}

static void method_section(page *pg)
{
    const gb_validation *v = pg->v;
    const gb_campaign *c = v->campaign;
    char buf[1024], a[32], b[32];
    keep(pg, gb_report_section(pg->r, "method", "Method"));
    snprintf(buf, sizeof buf,
             "Both recordings of a test go through the same code (paper Fig. 13): pulse edges of "
             "'%s' with sub-sample timing, the missing/extra pulse check (policy: %s), IAS and a "
             "monotone cubic spline theta(t), %zu uniform samples per worm revolution after an "
             "anti-alias low-pass, the TSA over the whole worm revolutions, its order spectrum "
             "and the amplitude at the mesh order %zu (Index_TSA).",
             c->tach_worm, c->pulses == GB_PULSES_REFUSE ? "refuse" : "repair and report",
             v->samples_per_rev, v->mesh_order);
    keep(pg, gb_report_paragraph(pg->r, buf));
    snprintf(buf, sizeof buf,
             "Transmission error: te = cos(phi_n) cos(lambda) R_g (theta_w Z_w / Z_g - theta_g) on "
             "the worm's angle grid (paper Eq. 22 without its kinematic part; phi_n = %s deg, "
             "lambda from the radii, R_g = %s m), a least-squares line removed; positive when the "
             "worm leads the gear, i.e. the model's mesh compression (docs/tach.md). The gear tape is %s.",
             fmt(v->te_geometry.pressure_angle_rad * 180.0 / M_PI, 4, a, sizeof a),
             fmt(v->te_geometry.gear_radius_m, 4, b, sizeof b),
             v->gear_tape_angles != NULL ? "calibrated on the tape calibration recording"
             : c->gear_tape_correction ? "corrected over gear revolutions" : "taken as ideal");
    keep(pg, gb_report_paragraph(pg->r, buf));
    {
        const gb_te_geometry *g = &v->te_geometry;
        const double lambda = gb_te_lead_angle(g);
        char t1[32], t2[32], t3[32];
        snprintf(buf, sizeof buf,
                 "Physical units. te is a length along the line of action (m; the charts use "
                 "\xC2\xB5m). The same TE at the worm is an angle: te Z_g / (Z_w cos(phi_n) "
                 "cos(lambda) R_g) = theta_w - (Z_g/Z_w) theta_g, the worm's lead over a rigid "
                 "pair, which with tan(lambda) = Z_w R_g / (Z_g R_w) is te / (cos(phi_n) "
                 "sin(lambda) R_w) (lambda = %s deg, R_w = %s m): 1 \xC2\xB5m of TE is %s "
                 "\xC2\xB5rad at the worm. Bench channels keep their recorded unit and model "
                 "channels theirs (bearing forces in N); axes state the unit with its scale "
                 "(\xC2\xB5m, 10\xE2\x81\xBB\xC2\xB3 m/s\xC2\xB2), so tick labels are plain numbers.",
                 fmt(lambda * 180.0 / M_PI, 4, t1, sizeof t1), fmt(g->worm_radius_m, 4, t2, sizeof t2),
                 fmt(te_rad_per_m(g), 4, t3, sizeof t3));
        keep(pg, gb_report_paragraph(pg->r, buf));
    }
    snprintf(buf, sizeof buf,
             "Model: the campaign's parameters ('%s', %s integrator, mu = %s, normal force %s) at "
             "each test's speed and torque, %s s recorded after the settling time, with ideal "
             "tapes synthesised as the DAQ records them.",
             c->params_path, gb_integrator_name(c->params.integrator),
             fmt(c->params.mu, 3, a, sizeof a),
             c->params.normal_force == GB_NORMAL_ELASTIC ? "elastic" : "total",
             fmt(isfinite(c->sim_duration_s) ? c->sim_duration_s : c->params.duration_s, 4, b, sizeof b));
    keep(pg, gb_report_paragraph(pg->r, buf));
    keep(pg, gb_report_paragraph(pg->r,
                                 "Check 1 normalises each TSA to zero mean and unit peak and aligns "
                                 "the model by the circular shift of maximum cross-correlation; "
                                 "nrmse is the RMS difference over the experiment's peak-to-peak. "
                                 "Check 2 divides each index series by its maximum; the trend "
                                 "agreement is the fraction of successive changes with the same "
                                 "sign. A metric is judged only where its tolerance is set."));
}

int gb_validation_write_report(const gb_validation *v, const char *path, const char *tool_version,
                               const char *date)
{
    if (v == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "validation report: NULL argument");
    const gb_campaign *c = v->campaign;
    const size_t S = v->samples_per_rev;
    char title[300];
    snprintf(title, sizeof title, "Validation of the worm gear LP model: %s", c->name);
    page pg = { gb_report_create(title), v, GB_OK };
    size_t *order = malloc((v->n_tests ? v->n_tests : 1) * sizeof *order);
    double *work = malloc(5 * S * sizeof *work);
    if (pg.r == NULL || order == NULL || work == NULL) {
        gb_report_destroy(pg.r);
        free(order);
        free(work);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    test_order(v, order);
    size_t cols = grid_columns(v);
    char sub[600];
    snprintf(sub, sizeof sub, "Campaign '%s' (%s), %zu tests: bench recordings vs the model's "
             "numerical bench, checks 1 and 2 of the paper's validation protocol", c->name, c->path,
             v->n_tests);
    keep(&pg, gb_report_set_subtitle(pg.r, sub));
    keep(&pg, gb_report_set_footer(pg.r, tool_version, date));
    summary_section(&pg);
    findings_section(&pg);
    check1_section(&pg, order, cols, work, work + S, work + 2 * S, work + 3 * S, work + 4 * S);
    ias_section(&pg, order, cols);
    orders_section(&pg, order, cols);
    check2_section(&pg);
    if (v->n_runups > 0)   /* check 3 (runup_report.c); a steady campaign's page is unchanged */
        keep(&pg, gbr_runup_section(pg.r, v));
    method_section(&pg);
    int rc = pg.rc;
    if (rc == GB_OK)
        rc = gb_report_write(pg.r, path);
    gb_report_destroy(pg.r);
    free(order);
    free(work);
    return rc;
}
