/* The check-3 section of report.html (docs/validate.md "Check 3"): per run-up test a
 * table of the order cuts' metrics, the bench's and the model's order maps side by side
 * (one SVG, each map a PNG colour image in dB under its own maximum, since the units
 * differ) and the cuts overlaid over speed, each divided by its median. */
#include "runup_report.h"

#include "campbell_figure.h"
#include "report_internal.h"
#include "svg_map.h"
#include "gearbench/error.h"
#include "gearbench/ordermap_run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAP_DB 60.0

/* One map in the box x0..x1, y0..y1 (orders across, speed up), its axes, the cut
 * orders as dashed lines and a title. */
static int one_map(gb_buf *b, const gb_ordermap_result *m, const double *cut_orders, size_t n_cut,
                   double x0, double x1, double y0, double y1, const char *title)
{
    const double lo = m->rpm[0], hi = m->rpm[m->n_rpm - 1];
    size_t rows = m->n_rpm < 2 ? 1 : (size_t)floor((hi - lo) / m->rpm_step + 0.5) + 1;
    if (rows > 1024)
        rows = 1024;
    const size_t cols = m->n_axis;
    const double *amp = m->channels[0].amplitude;
    unsigned char *px = gbr_calloc(rows * cols, 4);
    if (px == NULL)
        return gb_error_code();
    /* the scale from the orders above 0.5: the model's bearing forces carry their static
     * mean at order 0 (the bench's AC-coupled accelerometers do not) */
    double amax = 0.0;
    for (size_t r = 0; r < m->n_rpm; r++)
        for (size_t j = 0; j < cols; j++)
            if (m->axis[j] > 0.5)
                amax = fmax(amax, amp[r * cols + j]);
    for (size_t r = 0; r < m->n_rpm; r++) {
        size_t row = rows == 1 ? 0 : (size_t)floor((m->rpm[r] - lo) / (hi - lo) * (double)(rows - 1) + 0.5);
        unsigned char *p = px + (rows - 1 - row) * cols * 4;
        for (size_t j = 0; j < cols; j++) {
            double a = amp[r * cols + j];
            double db = amax > 0.0 && a > 0.0 ? fmin(0.0, 20.0 * log10(a / amax)) : -MAP_DB;
            gbr_viridis((db + MAP_DB) / MAP_DB, p + 4 * j);
            p[4 * j + 3] = 255;
        }
    }
    gb_buf uri = GB_BUF_INIT;
    int rc = gbr_png_data_uri(px, cols, rows, &uri);
    free(px);
    if (rc != GB_OK) {
        gb_buf_free(&uri);
        return rc;
    }
    const double dx = cols > 1 ? m->axis[1] - m->axis[0] : 1.0;
    const double ox0 = m->axis[0] - 0.5 * dx, ox1 = m->axis[cols - 1] + 0.5 * dx;
    const double ry0 = lo - 0.5 * m->rpm_step, ry1 = hi + 0.5 * m->rpm_step;
    const gbr_frame fr = { x0, x1, y0, y1, ox0, ox1, ry0, ry1 };
    gbr_svg_image(b, x0, y0, x1 - x0, y1 - y0, uri.data, NULL);
    gb_buf_free(&uri);
    for (size_t j = 0; j < n_cut; j++) {
        if (cut_orders[j] <= ox0 || cut_orders[j] >= ox1)
            continue;
        gbr_svg_line(b, gbr_frame_x(&fr, cut_orders[j]), y0, gbr_frame_x(&fr, cut_orders[j]), y1,
                     "stroke=\"#fff\" stroke-opacity=\"0.8\" stroke-dasharray=\"4 4\" stroke-width=\"1\"");
    }
    if ((rc = gbr_frame_axes(b, &fr, 6, NULL, "order (per worm revolution)", 36, 6, "rpm",
                             "worm speed", x0 - 52)) != GB_OK)
        return rc;
    char lab[200], unit[64], num[40];
    gb_format_unit(m->channels[0].unit, unit, sizeof unit);
    snprintf(lab, sizeof lab, "%s: 0 dB = %s %s peak", title, gb_format_number(amax, 3, num, sizeof num),
             unit);
    gbr_svg_text(b, 0.5 * (x0 + x1), y0 - 8, "middle", NULL, lab);
    return b->status;
}

/* Bench and model maps side by side, with one colour bar (both in dB under their own
 * maximum). */
static int maps_svg(const gb_runup_result *r, const gb_campaign *c, const double *orders, gb_buf *b)
{
    char t1[160], t2[160];
    snprintf(t1, sizeof t1, "bench %s", c->pairs[r->map_pair].bench);
    snprintf(t2, sizeof t2, "model %s", c->pairs[r->map_pair].model);
    gb_buf_append(b, "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 960 440\" class=\"gb-chart\" "
                     "role=\"img\" aria-label=\"order maps of the bench and the model\">");
    int rc = one_map(b, r->exp_map, orders, c->n_runup_orders, 80, 470, 30, 380, t1);
    if (rc == GB_OK)
        rc = one_map(b, r->num_map, orders, c->n_runup_orders, 545, 900, 30, 380, t2);
    unsigned char bar[256 * 4];
    for (int i = 0; i < 256; i++) {
        gbr_viridis(1.0 - i / 255.0, bar + 4 * i);
        bar[4 * i + 3] = 255;
    }
    gb_buf ubar = GB_BUF_INIT;
    if (rc == GB_OK)
        rc = gbr_png_data_uri(bar, 1, 256, &ubar);
    if (rc == GB_OK) {
        gb_buf_append(b, "<image x=\"915\" y=\"30\" width=\"14\" height=\"350\" preserveAspectRatio=\"none\" href=\"");
        gb_buf_append(b, ubar.data);
        gb_buf_append(b, "\"/>");
        for (int db = 0; db <= (int)MAP_DB; db += 20) {
            double y = 30.0 + db / MAP_DB * 350.0;
            char lab[16];
            snprintf(lab, sizeof lab, db == 0 ? "0 dB" : "\xe2\x88\x92%d", db);
            gbr_svg_text(b, 932, y + 4, "start", NULL, lab);
        }
        gb_buf_append(b, "</svg>");
        rc = b->status;
    }
    gb_buf_free(&ubar);
    return rc;
}

static const char *pass_class(int p)
{
    return p < 0 ? "muted" : p ? "pass" : "fail";
}

static const char *pass_text(int p)
{
    return p < 0 ? "not judged" : p ? "pass" : "fail";
}

static void keep(int *rc, int v)
{
    if (*rc == GB_OK && v != GB_OK)
        *rc = v;
}

static gb_chart *cut_chart(const gb_runup_result *r, const gb_runup_cut *cu, const gb_campaign *c,
                           const char *id, double *e, double *n)
{
    char title[160], sub[400], a[32];
    snprintf(title, sizeof title, "%s, order %s",
             cu->pair < c->n_pairs ? c->pairs[cu->pair].bench : "transmission error",
             gb_format_number(cu->order, 4, a, sizeof a));
    /* short (the table has the whole note): the correlation and the matched peaks */
    char peaks[96];
    if (cu->exp_peak && cu->num_peak)
        snprintf(peaks, sizeof peaks, "peaks: bench %.0f, model %.0f rpm", cu->exp_peak_rpm,
                 cu->num_peak_rpm);
    else if (cu->num_peak)
        snprintf(peaks, sizeof peaks, "model peak %.0f rpm, none on the bench", cu->num_peak_rpm);
    else
        snprintf(peaks, sizeof peaks, "no resonance in range");
    snprintf(sub, sizeof sub, "r = %.3f%s; %s", cu->correlation,
             cu->correlation_pass < 0 ? " (not judged)" : "", peaks);
    for (size_t g = 0; g < r->n_grid; g++) {
        e[g] = cu->excluded[g] || !(cu->exp_median > 0.0) ? NAN : cu->exp[g] / cu->exp_median;
        n[g] = cu->excluded[g] || !(cu->num_median > 0.0) ? NAN : cu->num[g] / cu->num_median;
    }
    gb_chart *ch = gb_chart_create(GB_CHART_LINE, title, "worm speed (rpm)", "amplitude / median");
    if (ch == NULL)
        return NULL;
    gb_series_style se = gb_style_experiment(), sn = gb_style_model();
    if (gb_chart_set_id(ch, id) != GB_OK || gb_chart_add_series(ch, "bench", r->rpm, e, r->n_grid, &se) != GB_OK ||
        gb_chart_add_series(ch, "model", r->rpm, n, r->n_grid, &sn) != GB_OK ||
        gb_chart_set_subtitle(ch, sub) != GB_OK ||
        (cu->num_peak && gb_chart_add_reference(ch, GB_AXIS_X, cu->num_peak_rpm, "model peak") != GB_OK) ||
        (cu->exp_peak && gb_chart_add_reference(ch, GB_AXIS_X, cu->exp_peak_rpm, "bench peak") != GB_OK)) {
        gb_chart_destroy(ch);
        return NULL;
    }
    return ch;
}

/* The Campbell diagram of run-up i (docs/validate.md "Check 3"): the one `campbell
 * --recording` draws (src/report/campbell_bench.c), over the bench's rpm-frequency map of
 * the maps' channel, with the modes of the model the test simulated, and its crossings'
 * table with the bench's resonance speed beside each. */
static int campbell_part(gb_report *rep, const gb_validation *v, const gb_runup_result *r, size_t i)
{
    const gb_campaign *c = v->campaign;
    const gb_campbell *cb = r->campbell;
    gb_campbell_bench_options bo;
    gb_campbell_bench_options_init(&bo);
    gb_campbell_bench *bench = gbr_campbell_bench_borrow(r->campbell_map, r->test->recording, c->tach_worm,
                                                         bo.peak_window);
    if (bench == NULL)
        return gb_error_code();
    int rc = gb_campbell_bench_peaks(bench, cb);
    char id[64], buf[1024], a[40], b[40], d[40];
    gb_buf svg = GB_BUF_INIT;
    snprintf(id, sizeof id, "c3-%zu", i);
    if (rc == GB_OK)
        rc = gbr_campbell_figure(cb, bench, 0, id, &svg);
    if (rc == GB_OK) {
        const gb_ordermap_result *m = r->campbell_map;
        snprintf(id, sizeof id, "runup-campbell-%zu", i);
        snprintf(buf, sizeof buf, "Campbell diagram of %s: the bench's rpm-frequency map of '%s' (colours, dB "
                 "re its largest amplitude above half the lowest line's frequency; frames of %zu samples, "
                 "%s Hz lines, %zu speed bins of %s rpm), the natural frequencies of the model this test simulated at %s N m (solid), the mesh "
                 "order lines f = h Z_w rpm / 60 (dashed), the model's crossings (circles) and the bench's "
                 "largest response along the line within %g %% of each (diamonds: red a resonance, grey "
                 "dashed no peak in the window).", r->test->name, m->channels[0].name, m->frame_len,
                 gb_format_number(m->fs / (double)m->frame_len, 4, a, sizeof a), m->n_rpm,
                 gb_format_number(m->rpm_step, 4, b, sizeof b),
                 gb_format_number(cb->torque_Nm[0], 4, d, sizeof d), 100.0 * bench->peak_window);
        rc = gbr_report_add_svg(rep, id, svg.data, buf);
    }
    gb_buf_free(&svg);
    if (rc == GB_OK && cb->n_crossings == 0) {
        /* the lowest mode and where the lowest line would meet it */
        double f1 = cb->frequency_hz[0], top = 0.0;
        for (size_t l = 0; l < cb->n_lines; l++)
            top = fmax(top, cb->lines[l].order);
        snprintf(buf, sizeof buf, "No order line crosses a mode of the model between %s and %s rpm: its "
                 "lowest mode is at %s Hz (%s), which the highest line drawn (order %g) meets at %s rpm.",
                 gb_format_number(cb->rpm[0], 5, a, sizeof a),
                 gb_format_number(cb->rpm[cb->n_speeds - 1], 5, b, sizeof b),
                 gb_format_number(f1, 5, d, sizeof d), cb->dof[0], top,
                 gb_format_number(60.0 * f1 / top, 5, (char[40]){ 0 }, 40));
        rc = gb_report_paragraph(rep, buf);
    } else if (rc == GB_OK) {
        snprintf(id, sizeof id, "runup-crossings-%zu", i);
        snprintf(buf, sizeof buf, "Crossings of %s: where a mesh order line meets a mode of the model, and "
                 "the bench's largest response along that line near it (the map's speed bin)",
                 r->test->name);
        rc = gbr_campbell_table(rep, cb, bench, id, buf);
    }
    gb_campbell_bench_destroy(bench);
    return rc;
}

int gbr_runup_section(gb_report *rep, const gb_validation *v)
{
    const gb_campaign *c = v->campaign;
    int rc = GB_OK;
    char buf[1024], id[64];
    keep(&rc, gb_report_section(rep, "check3", "Check 3: order cuts over a run-up"));
    snprintf(buf, sizeof buf,
             "A run-up test's bench recording is tracked in the angle domain (computed order "
             "tracking, windows of 8 worm revolutions) at the multiples %s of the mesh order "
             "Z_w = %zu; the model is simulated over the same speed law and tracked the same "
             "way. Both cuts are read on a common speed grid and divided by their medians "
             "(accelerations against bearing forces: only shapes compare). The correlation is "
             "over speed; a resonance peak is an interior maximum at least 1.5 times its higher "
             "base, the model's matched to the bench's nearest in speed.%s",
             c->n_runup_orders == 2 && c->runup_orders[0] == 1.0 && c->runup_orders[1] == 2.0 ? "1x, 2x"
                                                                                              : "(see the table)",
             v->mesh_order,
             isnan(c->line_frequency_hz) ? "" : " Speeds where a cut's frequency meets a multiple "
                                                "of the line frequency are left out (gaps).");
    keep(&rc, gb_report_paragraph(rep, buf));
    size_t maxg = 1;
    for (size_t i = 0; i < v->n_runups; i++)
        maxg = v->runups[i].n_grid > maxg ? v->runups[i].n_grid : maxg;
    double *e = malloc(maxg * sizeof *e), *n = malloc(maxg * sizeof *n);
    if (e == NULL || n == NULL) {
        free(e);
        free(n);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < v->n_runups && rc == GB_OK; i++) {
        const gb_runup_result *r = &v->runups[i];
        char a[32], b[32], d[32], title[200];
        snprintf(title, sizeof title, "%s (%s N m)", r->test->name,
                 gb_format_number(r->test->gear_torque_Nm, 4, a, sizeof a));
        snprintf(id, sizeof id, "runup-%zu", i);
        keep(&rc, gb_report_subsection(rep, id, title));
        snprintf(buf, sizeof buf, "Check 3 %s. Bench %s to %s rpm; the model's speed law: %s (%s). "
                 "Common grid: %zu speeds.", r->pass ? "passes" : "fails",
                 gb_format_number(r->exp_min_rpm, 5, a, sizeof a),
                 gb_format_number(r->exp_max_rpm, 5, b, sizeof b), r->speed_law,
                 r->law_from_tach ? "the straight ramp fitted to the worm tach" : "the campaign's",
                 r->n_grid);
        keep(&rc, gb_report_note(rep, r->pass ? "pass" : "fail", buf));
        (void)d;
        static const char *const heads[] = { "pair", "order", "correlation", "speeds", "peaks",
                                             "peak speed diff.", "peak height ratio", "verdict" };
        snprintf(id, sizeof id, "runup-table-%zu", i);
        keep(&rc, gb_report_table_begin(rep, id, "Order cuts, bench against model", heads, 8));
        for (size_t k = 0; k < r->n_cuts && rc == GB_OK; k++) {
            const gb_runup_cut *cu = &r->cuts[k];
            char pair[160], order[32], corr[32], used[32], sd[32], pr[32], verdict[64];
            if (cu->pair < c->n_pairs)
                snprintf(pair, sizeof pair, "%s / %s", c->pairs[cu->pair].bench, c->pairs[cu->pair].model);
            else
                snprintf(pair, sizeof pair, "TE / TE (two tachs)");
            snprintf(order, sizeof order, "%gx (%g)", cu->multiple, cu->order);
            gb_format_number(cu->correlation, 4, corr, sizeof corr);
            snprintf(used, sizeof used, "%zu of %zu", cu->n_used, r->n_grid);
            if (isnan(cu->peak_speed_difference))
                snprintf(sd, sizeof sd, "\xE2\x80\x94");
            else
                snprintf(sd, sizeof sd, "%.2f %%", 100.0 * cu->peak_speed_difference);
            if (isnan(cu->peak_ratio))
                snprintf(pr, sizeof pr, "\xE2\x80\x94");
            else
                gb_format_number(cu->peak_ratio, 3, pr, sizeof pr);
            int all = cu->correlation_pass == 0 || cu->peak_speed_pass == 0 || cu->peak_ratio_pass == 0
                      ? 0 : (cu->correlation_pass < 0 && cu->peak_speed_pass < 0 && cu->peak_ratio_pass < 0 ? -1 : 1);
            snprintf(verdict, sizeof verdict, "%s", pass_text(all));
            const char *cells[8] = { pair, order, corr, used, cu->peak_note, sd, pr, verdict };
            const char *cls[8] = { NULL, NULL, pass_class(cu->correlation_pass), "num", NULL,
                                   pass_class(cu->peak_speed_pass), pass_class(cu->peak_ratio_pass),
                                   pass_class(all) };
            keep(&rc, gb_report_table_row(rep, cells, cls));
        }
        keep(&rc, gb_report_table_end(rep));
        if (rc != GB_OK)
            break;
        double orders[8];
        for (size_t j = 0; j < c->n_runup_orders; j++)
            orders[j] = c->runup_orders[j] * (double)v->mesh_order;
        gb_buf svg = GB_BUF_INIT;
        rc = maps_svg(r, c, orders, &svg);
        if (rc == GB_OK) {
            snprintf(id, sizeof id, "runup-maps-%zu", i);
            snprintf(buf, sizeof buf, "Order maps over the run-up of %s: the bench's '%s' (left) and "
                     "the model's '%s' (right), each in dB under its own largest amplitude above order "
                     "0.5 (the model's static force at order 0 is clipped); dashed lines: the orders "
                     "of the cuts.", r->test->name, c->pairs[r->map_pair].bench,
                     c->pairs[r->map_pair].model);
            rc = gbr_report_add_svg(rep, id, svg.data, buf);
        }
        gb_buf_free(&svg);
        if (rc == GB_OK && r->campbell != NULL && r->campbell_map != NULL) {
            rc = campbell_part(rep, v, r, i);
        } else if (rc == GB_OK && r->campbell_note[0] != '\0') {
            snprintf(buf, sizeof buf, "No Campbell diagram: %s", r->campbell_note);
            rc = gb_report_note(rep, "warn", buf);
        }
        snprintf(id, sizeof id, "grid-runup-%zu", i);
        keep(&rc, gb_report_grid_begin(rep, id, 2, 0, 0, "The order cuts over speed, each over its "
                                       "median: bench solid, model dotted; gaps: left out"));
        for (size_t k = 0; k < r->n_cuts && rc == GB_OK; k++) {
            snprintf(id, sizeof id, "cut-%zu-%zu", i, k);
            gb_chart *ch = cut_chart(r, &r->cuts[k], c, id, e, n);
            if (ch == NULL) {
                rc = gb_error_code() != GB_OK ? gb_error_code() : GB_ENOMEM;
                break;
            }
            rc = gb_report_add_chart(rep, ch, NULL);
        }
        keep(&rc, gb_report_grid_end(rep));
    }
    free(e);
    free(n);
    return rc;
}
