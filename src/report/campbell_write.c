/* The Campbell diagram written out (gearbench/results.h, docs/campbell.md): its JSON
 * document, the CSV of the crossings, and a page with the diagram drawn by the SVG
 * chart code (modes solid, order lines dashed, crossings marked) and the crossings'
 * table. The numbers come from src/model/campbell.c. */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/report.h"
#include "gearbench/version.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static json_t *num(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

/* the column of mode j over the speeds */
static json_t *mode_column(const gb_campbell *c, size_t j, int damping)
{
    json_t *a = json_array();
    for (size_t i = 0; a != NULL && i < c->n_speeds; i++)
        if (json_array_append_new(a, num((damping ? c->damping_ratio : c->frequency_hz)[i * c->n_modes + j])))
            return json_decref(a), NULL;
    return a;
}

static void line_name(const gb_campbell_line *l, char *buf, size_t n)
{
    char o[32];
    gb_format_number(l->order, 6, o, sizeof o);
    if (l->harmonic > 0)
        snprintf(buf, n, "mesh x%d (order %s)", l->harmonic, o);
    else
        snprintf(buf, n, "order %s", o);
}

json_t *gb_campbell_json(const gb_campbell *c)
{
    if (c == NULL)
        return NULL;
    json_t *doc = json_object(), *modes = json_array(), *lines = json_array(),
           *xs = json_array(), *dofs;
    if (doc == NULL || modes == NULL || lines == NULL || xs == NULL)
        goto fail_all;
    int bad = gb_json_set(doc, "rpm", gb_json_doubles(c->rpm, c->n_speeds)) ||
              gb_json_set(doc, "torque_Nm", gb_json_doubles(c->torque_Nm, c->n_speeds)) ||
              gb_json_set(doc, "depends_on", gb_json_text("torque")) ||
              gb_json_set(doc, "torque_varies", json_boolean(c->torque_varies)) ||
              gb_json_set(doc, "modes", modes) || gb_json_set(doc, "lines", lines) ||
              gb_json_set(doc, "crossings", xs);
    if (bad) {
        json_decref(doc);
        return NULL;
    }
    for (size_t j = 0; j < c->n_modes; j++) {
        json_t *m = json_object();
        if (m == NULL || json_array_append_new(modes, m))
            goto fail;
        if ((dofs = json_array()) == NULL)
            goto fail;
        for (size_t i = 0; i < c->n_speeds; i++)
            json_array_append_new(dofs, gb_json_text(c->dof[i * c->n_modes + j]));
        if (gb_json_set(m, "mode", json_integer((json_int_t)j + 1)) ||
            gb_json_set(m, "frequency_hz", mode_column(c, j, 0)) ||
            gb_json_set(m, "damping_ratio", mode_column(c, j, 1)) ||
            gb_json_set(m, "dof", dofs))
            goto fail;
    }
    for (size_t l = 0; l < c->n_lines; l++) {
        json_t *o = json_object();
        if (o == NULL || json_array_append_new(lines, o) ||
            gb_json_set(o, "order", json_real(c->lines[l].order)) ||
            gb_json_set(o, "harmonic", json_integer(c->lines[l].harmonic)))
            goto fail;
    }
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        json_t *o = json_object();
        if (o == NULL || json_array_append_new(xs, o) ||
            gb_json_set(o, "order", json_real(c->lines[x->line].order)) ||
            gb_json_set(o, "harmonic", json_integer(c->lines[x->line].harmonic)) ||
            gb_json_set(o, "mode", json_integer((json_int_t)x->mode + 1)) ||
            gb_json_set(o, "dof", gb_json_text(x->dof)) ||
            gb_json_set(o, "rpm", num(x->rpm)) ||
            gb_json_set(o, "frequency_hz", num(x->frequency_hz)) ||
            gb_json_set(o, "damping_ratio", num(x->damping_ratio)) ||
            gb_json_set(o, "torque_Nm", num(x->torque_Nm)))
            goto fail;
    }
    return doc;
fail_all:
    json_decref(modes);
    json_decref(lines);
    json_decref(xs);
fail:
    json_decref(doc);
    return NULL;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

static int write_csv(const gb_campbell *c, const char *path)
{
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL)
        return gb_error_code();
    FILE *fp = gb_atomic_stream(f);
    fputs("order,harmonic,mode,dof,rpm,frequency_hz,damping_ratio,torque_Nm\n", fp);
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        fprintf(fp, "%.17g,%d,%zu,%s,%.17g,%.17g,%.17g,%.17g\n", c->lines[x->line].order,
                c->lines[x->line].harmonic, x->mode + 1, x->dof, x->rpm, x->frequency_hz,
                x->damping_ratio, x->torque_Nm);
    }
    return gb_atomic_commit(f);
}

/* the frequency axis: up to the highest order line at the top speed (the modes above
 * cannot be crossed in the range), at least the lowest mode */
static double top_frequency(const gb_campbell *c)
{
    double top = 0.0, rmax = c->rpm[c->n_speeds - 1];
    for (size_t l = 0; l < c->n_lines; l++)
        top = fmax(top, c->lines[l].order * rmax / 60.0);
    for (size_t i = 0; i < c->n_speeds; i++)
        top = fmax(top, c->frequency_hz[i * c->n_modes]);
    return 1.05 * top;
}

static gb_chart *diagram(const gb_campbell *c, const char *subtitle)
{
    gb_chart *ch = gb_chart_create(GB_CHART_LINE, "Campbell diagram", "worm speed",
                                   "frequency");
    if (ch == NULL)
        return NULL;
    const size_t ns = c->n_speeds, nm = c->n_modes;
    double *y = malloc(ns * sizeof *y);
    int rc = y == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    const double top = top_frequency(c);
    size_t colour = 0;
    for (size_t j = 0; j < nm && rc == GB_OK; j++) {
        if (c->frequency_hz[j] > top && c->frequency_hz[(ns - 1) * nm + j] > top)
            continue;   /* above every line: no crossing to see */
        for (size_t i = 0; i < ns; i++)
            y[i] = c->frequency_hz[i * nm + j];
        char name[48];
        snprintf(name, sizeof name, "mode %zu (%s)", j + 1, c->dof[j]);
        gb_series_style st = gb_style_palette(colour++);
        st.line_width = 2.0;
        rc = gb_chart_add_series(ch, name, c->rpm, y, ns, &st);
    }
    for (size_t l = 0; l < c->n_lines && rc == GB_OK; l++) {
        const double x[2] = {c->rpm[0], c->rpm[ns - 1]};
        const double f[2] = {c->lines[l].order * x[0] / 60.0, c->lines[l].order * x[1] / 60.0};
        char name[64];
        line_name(&c->lines[l], name, sizeof name);
        /* the mesh orders dashed, the orders asked dotted */
        gb_series_style st = { .color = "#555555", .line_width = 1.25,
                               .dash = c->lines[l].harmonic > 0 ? GB_DASH_DASHED : GB_DASH_DOTTED };
        rc = gb_chart_add_series(ch, name, x, f, 2, &st);
    }
    if (rc == GB_OK && c->n_crossings > 0) {
        double *xr = malloc(c->n_crossings * sizeof *xr), *xf = malloc(c->n_crossings * sizeof *xf);
        if (xr == NULL || xf == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        } else {
            for (size_t k = 0; k < c->n_crossings; k++) {
                xr[k] = c->crossings[k].rpm;
                xf[k] = c->crossings[k].frequency_hz;
            }
            gb_series_style st = { .color = "#000000", .dash = GB_DASH_NONE,
                                   .marker = GB_MARKER_CIRCLE };
            rc = gb_chart_add_series(ch, "crossings", xr, xf, c->n_crossings, &st);
        }
        free(xr);
        free(xf);
    }
    free(y);
    if (rc == GB_OK)
        rc = gb_chart_set_format(ch, GB_AXIS_X, GB_TICKS_AUTO, "rpm");
    if (rc == GB_OK)
        rc = gb_chart_set_format(ch, GB_AXIS_Y, GB_TICKS_AUTO, "Hz");
    if (rc == GB_OK)
        rc = gb_chart_set_range(ch, GB_AXIS_Y, 0.0, top, 0);
    if (rc == GB_OK)
        rc = gb_chart_set_subtitle(ch, subtitle);
    if (rc != GB_OK) {
        gb_chart_destroy(ch);
        return NULL;
    }
    return ch;
}

static int page(const gb_campbell *c, const char *path, const char *tool_version)
{
    gb_report *rep = gb_report_create("gearbench campbell: the model's modes over speed");
    if (rep == NULL)
        return gb_error_code();
    char a[64], b[64], sub[192], buf[256];
    const size_t ns = c->n_speeds;
    snprintf(sub, sizeof sub, "%s to %s rpm; %s", gb_format_number(c->rpm[0], 6, a, sizeof a),
             gb_format_number(c->rpm[ns - 1], 6, b, sizeof b),
             c->torque_varies ? "torque from the run-up's laws" : "one operating point");
    int rc = gb_report_set_subtitle(rep, sub);
    if (rc == GB_OK)
        rc = gb_report_set_footer(rep, tool_version, NULL);
    if (rc == GB_OK)
        rc = gb_report_section(rep, "diagram", "Diagram");
    if (rc == GB_OK) {
        if (c->torque_varies)
            snprintf(buf, sizeof buf, "%s to %s N m along the speed law",
                     gb_format_number(c->torque_Nm[0], 6, a, sizeof a),
                     gb_format_number(c->torque_Nm[ns - 1], 6, b, sizeof b));
        else
            snprintf(buf, sizeof buf, "%s N m at every speed",
                     gb_format_number(c->torque_Nm[0], 6, a, sizeof a));
        rc = gb_report_fact(rep, "torque", buf);
    }
    if (rc == GB_OK)
        rc = gb_report_fact(rep, "the modes depend on",
                            "the torque only (static mesh compression -> tangent mesh stiffness); "
                            "the speed does not enter the model's mass or stiffness");
    if (rc == GB_OK) {
        snprintf(buf, sizeof buf, "%zu", c->n_crossings);
        rc = gb_report_fact(rep, "crossings in the range", buf);
    }
    if (rc == GB_OK) {
        gb_chart *ch = diagram(c, sub);
        rc = ch == NULL ? gb_error_code()
                        : gb_report_add_chart(rep, ch,
                                              "Natural frequencies of the model (solid), order "
                                              "lines f = k rpm / 60 (dashed) and their crossings "
                                              "(circles). Modes above every order line are left out.");
    }
    if (rc == GB_OK)
        rc = gb_report_section(rep, "crossings", "Crossings");
    static const char *const head[] = {"line", "order", "mode", "DOF", "rpm", "frequency (Hz)",
                                       "damping ratio", "torque (N m)"};
    static const char *const cls[] = {NULL, "num", "num", NULL, "num", "num", "num", "num"};
    if (rc == GB_OK)
        rc = gb_report_table_begin(rep, "crossing-table",
                                   "Where an order line meets a mode: order rpm / 60 = f_mode(rpm)",
                                   head, 8);
    for (size_t k = 0; k < c->n_crossings && rc == GB_OK; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        char s[8][64];
        line_name(&c->lines[x->line], s[0], sizeof s[0]);
        gb_format_number(c->lines[x->line].order, 6, s[1], sizeof s[1]);
        snprintf(s[2], sizeof s[2], "%zu", x->mode + 1);
        snprintf(s[3], sizeof s[3], "%s", x->dof);
        gb_format_number(x->rpm, 7, s[4], sizeof s[4]);
        gb_format_number(x->frequency_hz, 7, s[5], sizeof s[5]);
        gb_format_number(x->damping_ratio, 3, s[6], sizeof s[6]);
        gb_format_number(x->torque_Nm, 6, s[7], sizeof s[7]);
        const char *cells[8];
        for (int i = 0; i < 8; i++)
            cells[i] = s[i];
        rc = gb_report_table_row(rep, cells, cls);
    }
    if (rc == GB_OK)
        rc = gb_report_table_end(rep);
    if (rc == GB_OK)
        rc = gb_report_write(rep, path);
    gb_report_destroy(rep);
    return rc;
}

int gb_campbell_write(const gb_campbell *c, const char *path, const char *tool_version)
{
    if (c == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "campbell: NULL argument");
    if (ends_with(path, ".json")) {
        json_t *doc = gb_campbell_json(c);
        if (doc == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        int rc = gb_json_write_file(doc, path);
        json_decref(doc);
        return rc;
    }
    if (ends_with(path, ".csv"))
        return write_csv(c, path);
    if (ends_with(path, ".html") || ends_with(path, ".htm"))
        return page(c, path, tool_version != NULL ? tool_version : "gearbench " GB_VERSION);
    return gb_error_set(GB_EINVAL, "'%s': a Campbell diagram is written as .json, .csv or .html",
                        path);
}
