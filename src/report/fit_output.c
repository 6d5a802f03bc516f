/* The calibration's outputs (docs/fit.md, "Outputs"): fit.json, the calibrated
 * params.ini, the summary page fit.html, and gb_fit_to_dir, which fits and publishes
 * DIR/fit.json, DIR/params.ini, DIR/before/ and DIR/after/ (the validation of the start
 * and of the calibrated model) and DIR/fit.html as one folder (gearbench/output.h).
 * The fit itself is src/validate/fit.c. */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/report.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}


/* "; KEY = START, the start: not identifiable" and the reason on comment lines of at
 * most 90 characters (the parameter file's reader refuses lines over 198) */
static void write_reason(FILE *f, const gb_fit_param *p)
{
    fprintf(f, ";   %s = %.6g, the start: not identifiable:\n", p->key, p->start);
    const char *s = p->reason;
    while (*s != '\0') {
        size_t n = strlen(s);
        if (n > 80) {
            n = 80;
            while (n > 40 && s[n] != ' ')
                n--;
            if (s[n] != ' ')
                n = 80;
        }
        fprintf(f, ";     %.*s\n", (int)n, s);
        s += n;
        while (*s == ' ')
            s++;
    }
}
/* set and steal; non-zero on failure */
static int jset(json_t *o, const char *key, json_t *v)
{
    return v == NULL || gb_json_set(o, key, v) != 0;
}

static const char *eval_kind_name(gb_fit_eval_kind k)
{
    return k == GB_FIT_EVAL_F ? "f" : k == GB_FIT_EVAL_JACOBIAN ? "jacobian" : "final";
}

json_t *gb_fit_json(const gb_fit_result *r, const gb_campaign *c, const gb_fit_options *opt,
                    const char *tool_version)
{
    gb_fit_options defaults;
    if (opt == NULL) {
        gb_fit_options_init(&defaults);
        opt = &defaults;
    }
    const size_t P = r->n_params;
    json_t *doc = json_object(), *o;
    if (doc == NULL)
        return NULL;
    int bad = jset(doc, "schema_version", json_integer(GB_FIT_SCHEMA_VERSION));
    bad |= jset(doc, "format", gb_json_text("gearbench-fit"));
    bad |= jset(doc, "tool", gb_json_text(tool_version ? tool_version : "gearbench " GB_VERSION));
    if (c != NULL) {
        bad |= jset(doc, "campaign", o = json_object());
        if (o != NULL) {
            bad |= jset(o, "name", gb_json_text(c->name));
            bad |= jset(o, "path", gb_json_text(c->path));
            bad |= jset(o, "params", gb_json_text(c->params_path));
            bad |= jset(o, "tests", json_integer((json_int_t)c->n_tests));
            bad |= jset(o, "pairs", json_integer((json_int_t)c->n_pairs));
        }
    }
    bad |= jset(doc, "parameters", o = json_object());
    for (size_t k = 0; o != NULL && k < P; k++) {
        const gb_fit_param *p = &r->params[k];
        json_t *e = json_object();
        bad |= jset(o, p->key, e);
        if (e == NULL)
            break;
        bad |= jset(e, "start", jnum(p->start));
        bad |= jset(e, "value", jnum(p->value));
        bad |= jset(e, "stderr", jnum(p->std_error));
        bad |= jset(e, "identifiable", json_boolean(p->identifiable));
        bad |= jset(e, "reason", gb_json_text(p->reason));
        bad |= jset(e, "calibrated", jnum(p->identifiable ? p->value : p->start));
        bad |= jset(e, "lo", jnum(p->lo));
        bad |= jset(e, "hi", jnum(p->hi));
        bad |= jset(e, "unit", gb_json_text(p->unit ? p->unit : ""));
        bad |= jset(e, "transform", gb_json_text(p->log_scale ? "log-logistic" : "logistic"));
        bad |= jset(e, "sensitivity", jnum(p->sensitivity));
    }
    json_t *keys = json_array(), *mat = json_array();
    bad |= jset(doc, "correlation", o = json_object());
    if (o != NULL) {
        bad |= jset(o, "keys", keys);
        bad |= jset(o, "matrix", mat);
    } else {
        json_decref(keys);
        json_decref(mat);
        keys = mat = NULL;
    }
    for (size_t a = 0; keys != NULL && mat != NULL && a < P; a++) {
        json_array_append_new(keys, gb_json_text(r->params[a].key));
        json_array_append_new(mat, gb_json_doubles(r->correlation + a * P, P));
    }
    bad |= jset(doc, "singular_values", gb_json_doubles(r->singular_values, P));
    bad |= jset(doc, "objective", o = json_object());
    if (o != NULL) {
        json_t *t = json_array();
        if (t != NULL) {
            if (opt->use_te)
                json_array_append_new(t, gb_json_text("te"));
            if (opt->use_shapes)
                json_array_append_new(t, gb_json_text("shapes"));
            if (opt->use_trends)
                json_array_append_new(t, gb_json_text("trends"));
        }
        bad |= jset(o, "terms", t);
        bad |= jset(o, "residuals", json_integer((json_int_t)r->n_residuals));
        bad |= jset(o, "te_residuals", json_integer((json_int_t)r->n_te));
        bad |= jset(o, "shape_residuals", json_integer((json_int_t)r->n_shape));
        bad |= jset(o, "trend_residuals", json_integer((json_int_t)r->n_trend));
        bad |= jset(o, "dof", json_integer((json_int_t)r->dof));
        bad |= jset(o, "noise_floor", json_real(GB_FIT_NOISE_FLOOR));
        bad |= jset(o, "chi2_start", jnum(r->chi2_start));
        bad |= jset(o, "chi2", jnum(r->chi2));
        bad |= jset(o, "reduced_chi2", jnum(r->reduced_chi2));
        bad |= jset(o, "covariance_scale", jnum(r->reduced_chi2 > 1.0 ? r->reduced_chi2 : 1.0));
    }
    bad |= jset(doc, "solver", o = json_object());
    if (o != NULL) {
        bad |= jset(o, "method", gb_json_text("gsl_multifit_nlinear: trust region, Levenberg-Marquardt "
                                             "with geodesic acceleration, forward-difference Jacobian"));
        bad |= jset(o, "iterations", json_integer((json_int_t)r->iterations));
        bad |= jset(o, "converged", json_boolean(r->converged));
        bad |= jset(o, "status", gb_json_text(r->status));
        bad |= jset(o, "max_iter", json_integer(opt->max_iter));
        bad |= jset(o, "xtol", json_real(opt->xtol));
        bad |= jset(o, "gtol", json_real(opt->gtol));
        bad |= jset(o, "ftol", json_real(opt->ftol));
        bad |= jset(o, "fd_step", json_real(opt->fd_step));
        bad |= jset(o, "periodic_records", json_boolean(opt->periodic));
        bad |= jset(o, "rcond", json_real(GB_FIT_RCOND));
        bad |= jset(o, "max_rel_stderr", json_real(GB_FIT_MAX_REL_STDERR));
    }
    bad |= jset(doc, "cost_history", gb_json_doubles(r->cost_history, r->n_cost));
    json_t *ev = json_array();
    bad |= jset(doc, "evaluations", ev);
    for (size_t i = 0; ev != NULL && i < r->n_evals; i++) {
        const gb_fit_eval *e = &r->evals[i];
        json_t *x = json_object();
        if (x == NULL || json_array_append_new(ev, x) != 0) {
            bad = 1;
            break;
        }
        bad |= jset(x, "kind", gb_json_text(eval_kind_name(e->kind)));
        bad |= jset(x, "param", e->param >= 0 ? gb_json_text(r->params[e->param].key) : json_null());
        bad |= jset(x, "chi2", jnum(e->chi2));
        bad |= jset(x, "seconds", jnum(e->seconds));
    }
    if (c != NULL && c->n_tests == r->n_tests) {
        json_t *nz = json_array();
        bad |= jset(doc, "noise", nz);
        for (size_t i = 0; nz != NULL && i < r->n_tests; i++) {
            json_t *x = json_object(), *ch = json_object();
            if (x == NULL || ch == NULL || json_array_append_new(nz, x) != 0) {
                json_decref(ch);
                bad = 1;
                break;
            }
            bad |= jset(x, "test", gb_json_text(c->tests[i].name));
            bad |= jset(x, "te_m", jnum(r->te_noise[i]));
            json_t *ord = json_array();   /* the TE's weight per order 1..K (te_order_noise) */
            bad |= jset(x, "te_orders_m", ord);
            for (size_t k = 0; ord != NULL && r->te_order_noise != NULL && k < r->n_te_orders; k++)
                bad |= json_array_append_new(ord, jnum(r->te_order_noise[i * r->n_te_orders + k])) != 0;
            bad |= jset(x, "channels", ch);
            for (size_t k = 0; k < c->n_pairs; k++)
                bad |= jset(ch, c->pairs[k].bench, jnum(r->channel_noise[i * c->n_pairs + k]));
        }
    }
    bad |= jset(doc, "jobs", json_integer(r->jobs));
    bad |= jset(doc, "seconds", jnum(r->seconds));
    if (bad) {
        json_decref(doc);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    return doc;
}

int gb_fit_write_params(const gb_fit_result *r, const char *source, const char *path)
{
    gb_atomic_file *af = gb_atomic_open(path);
    if (af == NULL)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    fprintf(f, "; The model's parameters calibrated by `gearbench fit` (docs/fit.md) from\n; %s\n",
            source ? source : "the campaign's parameter file");
    fprintf(f, "; A free parameter the data do not determine keeps its start value.\n");
    for (size_t k = 0; k < r->n_params; k++) {
        const gb_fit_param *p = &r->params[k];
        if (p->identifiable)
            fprintf(f, ";   %s = %.6g +- %.2g (start %.6g)\n", p->key, p->value, p->std_error, p->start);
        else
            write_reason(f, p);
    }
    char section[64] = "";
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        const char *key = gb_params_key_name(i);
        char val[GB_PATH_MAX];
        if (gb_params_format(&r->calibrated, key, val, sizeof val) != GB_OK) {
            gb_atomic_abort(af);
            return gb_error_code();
        }
        if (val[0] == '\0')
            continue;   /* an absent optional value */
        const char *dot = strchr(key, '.');
        size_t sl = (size_t)(dot - key);
        if (strlen(section) != sl || strncmp(section, key, sl) != 0) {
            snprintf(section, sizeof section, "%.*s", (int)sl, key);
            fprintf(f, "\n[%s]\n", section);
        }
        if (strcmp(key, "stiffness.mesh_surface") == 0) {
            /* this file lives elsewhere: the surface by its absolute path */
            char abs[PATH_MAX];
            if (realpath(val, abs) != NULL)
                snprintf(val, sizeof val, "%s", abs);
        }
        fprintf(f, "%s = %s\n", dot + 1, val);
    }
    return gb_atomic_commit(af);
}

static void fmt(char *buf, size_t n, double x)
{
    if (isfinite(x))
        snprintf(buf, n, "%.5g", x);
    else
        snprintf(buf, n, "%s", isnan(x) ? "-" : "undetermined");
}

int gb_fit_write_report(const gb_fit_result *r, const gb_campaign *c, const gb_validation *before,
                        const gb_validation *after, const char *path, const char *tool_version,
                        const char *date)
{
    gb_report *rep = gb_report_create("Calibration of the model to the campaign");
    if (rep == NULL)
        return gb_error_code();
    char line[1024], a[64], b[64], d[64], e[64];
    int rc = GB_OK;
    snprintf(line, sizeof line, "campaign '%s' (%s), parameters %s", c->name, c->path, c->params_path);
    rc |= gb_report_set_subtitle(rep, line);
    rc |= gb_report_set_footer(rep, tool_version, date);
    rc |= gb_report_section(rep, "summary", "Summary");
    size_t n_id = 0;
    for (size_t k = 0; k < r->n_params; k++)
        n_id += r->params[k].identifiable != 0;
    snprintf(line, sizeof line, "%s after %zu iterations; %zu of %zu free parameters identifiable; "
             "chi2 %.6g -> %.6g (reduced %.4g on %zu degrees of freedom).", r->status, r->iterations,
             n_id, r->n_params, r->chi2_start, r->chi2, r->reduced_chi2, r->dof);
    rc |= gb_report_note(rep, r->converged && n_id == r->n_params ? "pass" : "warn", line);
    snprintf(line, sizeof line, "%zu (TE %zu, channel shapes %zu, index trends %zu)", r->n_residuals,
             r->n_te, r->n_shape, r->n_trend);
    rc |= gb_report_fact(rep, "residuals", line);
    snprintf(line, sizeof line, "%zu in %.1f s on %d threads", r->n_evals, r->seconds, r->jobs);
    rc |= gb_report_fact(rep, "model evaluations", line);
    rc |= gb_report_fact(rep, "validations", "before/report.html (the start), after/report.html "
                                             "(the calibrated params.ini)");
    rc |= gb_report_section(rep, "parameters", "Parameters");
    static const char *const ph[] = {"key", "start", "value", "stderr", "bounds", "identifiable", "reason"};
    rc |= gb_report_table_begin(rep, "params", "The free parameters (file units); a parameter the data "
                                "cannot determine keeps its start in params.ini.", ph, 7);
    for (size_t k = 0; k < r->n_params; k++) {
        const gb_fit_param *p = &r->params[k];
        char bounds[96];
        fmt(a, sizeof a, p->start);
        fmt(b, sizeof b, p->value);
        fmt(d, sizeof d, p->std_error);
        snprintf(bounds, sizeof bounds, "%.4g .. %.4g %s", p->lo, p->hi, p->unit ? p->unit : "");
        const char *cells[] = {p->key, a, b, d, bounds, p->identifiable ? "yes" : "no", p->reason};
        const char *cls[] = {NULL, "num", "num", "num", NULL, p->identifiable ? "pass" : "warn", NULL};
        rc |= gb_report_table_row(rep, cells, cls);
    }
    rc |= gb_report_table_end(rep);
    if (r->n_params > 1 && r->n_params <= 16) {
        const char *hdr[17];
        hdr[0] = "";
        for (size_t k = 0; k < r->n_params; k++)
            hdr[k + 1] = r->params[k].key;
        rc |= gb_report_table_begin(rep, "correlation", "Correlation of the estimates.", hdr,
                                    r->n_params + 1);
        char cellbuf[16][32];
        for (size_t i = 0; i < r->n_params; i++) {
            const char *cells[17];
            cells[0] = r->params[i].key;
            for (size_t k = 0; k < r->n_params; k++) {
                double v = r->correlation[i * r->n_params + k];
                if (isfinite(v))
                    snprintf(cellbuf[k], sizeof cellbuf[k], "%.3f", v);
                else
                    snprintf(cellbuf[k], sizeof cellbuf[k], "-");
                cells[k + 1] = cellbuf[k];
            }
            rc |= gb_report_table_row(rep, cells, NULL);
        }
        rc |= gb_report_table_end(rep);
    }
    line[0] = '\0';
    for (size_t k = 0; k < r->n_params; k++) {
        size_t len = strlen(line);
        snprintf(line + len, sizeof line - len, "%s%.4g", k ? ", " : "", r->singular_values[k]);
    }
    rc |= gb_report_fact(rep, "singular values of the scaled Jacobian", line);
    rc |= gb_report_section(rep, "cost", "Cost history");
    gb_chart *ch = gb_chart_create(GB_CHART_LINE, "chi2 per iteration", "iteration", "chi2");
    if (ch != NULL) {
        gb_series_style st = gb_style_palette(0);
        st.marker = GB_MARKER_CIRCLE;
        rc |= gb_chart_set_log(ch, GB_AXIS_Y, 1);
        rc |= gb_chart_add_series(ch, "chi2", NULL, r->cost_history, r->n_cost, &st);
        rc |= gb_report_add_chart_sized(rep, ch, "The sum of the squared weighted residuals at the "
                                        "start (0) and after each iteration.", 960, 320);
    } else {
        rc |= gb_error_code();
    }
    if (before != NULL && after != NULL && before->n_tests == after->n_tests) {
        rc |= gb_report_section(rep, "validation", "Check 1 before and after");
        static const char *const vh[] = {"test", "TE corr before", "TE corr after", "TE nrmse before",
                                         "TE nrmse after", "TE ratio before", "TE ratio after"};
        rc |= gb_report_table_begin(rep, "check1", "The TE's check 1 of the start and of the calibrated "
                                    "model (the whole reports: before/ and after/).", vh, 7);
        for (size_t i = 0; i < before->n_tests; i++) {
            const gb_test_result *tb = &before->tests[i], *ta = &after->tests[i];
            char c1[32], c2[32], c3[32], c4[32], c5[32], c6[32];
            snprintf(c1, sizeof c1, "%.4f", tb->te.correlation);
            snprintf(c2, sizeof c2, "%.4f", ta->te.correlation);
            snprintf(c3, sizeof c3, "%.4f", tb->te.nrmse);
            snprintf(c4, sizeof c4, "%.4f", ta->te.nrmse);
            snprintf(c5, sizeof c5, "%.4g", tb->te_magnitude_ratio);
            snprintf(c6, sizeof c6, "%.4g", ta->te_magnitude_ratio);
            const char *cells[] = {tb->test->name, c1, c2, c3, c4, c5, c6};
            const char *cls[] = {NULL, "num", "num", "num", "num", "num", "num"};
            rc |= gb_report_table_row(rep, cells, cls);
        }
        rc |= gb_report_table_end(rep);
        snprintf(line, sizeof line, "%zu of %zu checks failed before, %zu of %zu after.", before->failed,
                 before->checks, after->failed, after->checks);
        rc |= gb_report_paragraph(rep, line);
    }
    rc |= gb_report_section(rep, "method", "Method");
    snprintf(e, sizeof e, "%g", GB_FIT_NOISE_FLOOR);
    snprintf(line, sizeof line, "Weighted least squares (docs/fit.md): each residual is divided by the "
             "bench's noise, the spread between revolutions of its TSA as the standard error of a TSA "
             "sample, never below %s of the TSA's rms. The covariance is the inverse of the scaled "
             "J^T J at the solution, multiplied by the reduced chi2 when it exceeds 1.", e);
    rc |= gb_report_paragraph(rep, line);
    if (rc == GB_OK)
        rc = gb_report_write(rep, path);
    else
        rc = gb_error_code() != GB_OK ? gb_error_code() : gb_error_set(GB_ENOMEM, "out of memory");
    gb_report_destroy(rep);
    return rc;
}

/* a validation into DIR/<name>, and its lock file (beside it, inside the temporary
 * folder) removed */
static int validate_into(const gb_campaign *c, const char *tmp, const char *name,
                         const gb_fit_dir_options *o, gb_validation **v)
{
    char sub[GB_PATH_MAX], lock[GB_PATH_MAX];
    snprintf(sub, sizeof sub, "%s/%s", tmp, name);
    snprintf(lock, sizeof lock, "%s/.%s.lock", tmp, name);
    gb_validate_options vo;
    gb_validate_options_init(&vo);
    vo.jobs = o->fit.jobs;
    vo.tool_version = o->tool_version;
    vo.date = o->date;
    int rc = gb_validate_to_dir(c, sub, &vo, v);
    unlink(lock);
    return rc == GB_ECHECK ? GB_OK : rc;   /* a failed check is a result, written */
}

void gb_fit_dir_options_init(gb_fit_dir_options *o)
{
    if (o == NULL)
        return;
    memset(o, 0, sizeof *o);
    gb_fit_options_init(&o->fit);
}

int gb_fit_to_dir(const gb_campaign *c, const gb_fit_free *free_params, size_t n_free,
                  const gb_fit_dir_options *opt, const char *dir, gb_fit_result **out)
{
    if (out != NULL)
        *out = NULL;
    gb_fit_dir_options defaults;
    if (opt == NULL) {
        gb_fit_dir_options_init(&defaults);
        opt = &defaults;
    }
    if (c == NULL || dir == NULL)
        return gb_error_set(GB_EINVAL, "fit: NULL argument");
    gb_output_dir *od = gb_output_dir_begin(dir);
    if (od == NULL)
        return gb_error_code();
    gb_fit_result *r = NULL;
    gb_validation *before = NULL, *after = NULL;
    const char *version = opt->tool_version ? opt->tool_version : "gearbench " GB_VERSION;
    const char *tmp = gb_output_dir_temp(od);
    char path[GB_PATH_MAX];
    gb_campaign calibrated = *c;
    int rc = gb_fit_run(c, free_params, n_free, &opt->fit, &r);
    if (rc == GB_OK) {
        json_t *doc = gb_fit_json(r, c, &opt->fit, version);
        snprintf(path, sizeof path, "%s/fit.json", tmp);
        rc = doc == NULL ? gb_error_code() : gb_json_write_file(doc, path);
        json_decref(doc);
    }
    if (rc == GB_OK) {
        snprintf(path, sizeof path, "%s/params.ini", tmp);
        rc = gb_fit_write_params(r, c->params_path, path);
    }
    if (rc == GB_OK)
        rc = validate_into(c, tmp, "before", opt, &before);
    if (rc == GB_OK) {
        calibrated.params = r->calibrated;
        rc = validate_into(&calibrated, tmp, "after", opt, &after);
    }
    if (rc == GB_OK) {
        snprintf(path, sizeof path, "%s/fit.html", tmp);
        rc = gb_fit_write_report(r, c, before, after, path, version, opt->date);
    }
    gb_validation_destroy(before);
    gb_validation_destroy(after);
    if (rc == GB_OK)
        rc = gb_output_dir_commit(od);
    else
        gb_output_dir_abort(od);
    if (rc != GB_OK) {
        gb_fit_result_destroy(r);
        return rc;
    }
    if (out != NULL)
        *out = r;
    else
        gb_fit_result_destroy(r);
    return GB_OK;
}
