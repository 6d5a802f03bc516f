/* Order maps as files (docs/orders.md "Outputs"): the JSON document, the CSV table, the
 * HDF5 recording and the HTML page with each channel's map drawn as a colour image (a
 * PNG embedded as a data URI) inside an SVG figure with its axes, colour bar and order
 * lines, on the report page of src/report. */
#include "gearbench/ordermap_report.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/recording.h"
#include "report_internal.h"
#include "svg_map.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define DB_RANGE 60.0   /* the colour scale: 0 to -60 dB re the channel's largest amplitude */

static const char *axis_key(const gb_ordermap_result *r)
{
    return r->frequency ? "frequency_hz" : "orders";
}

static json_t *sizes(const size_t *x, size_t n)
{
    json_t *a = json_array();
    for (size_t i = 0; a != NULL && i < n; i++)
        if (json_array_append_new(a, json_integer((json_int_t)x[i])) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

static int set(json_t *o, const char *key, json_t *v)
{
    return v == NULL || gb_json_set(o, key, v) != 0 ? -1 : 0;
}

json_t *gb_ordermap_json(const gb_ordermap_result *r, const char *tach)
{
    if (r == NULL) {
        gb_error_set(GB_EINVAL, "order map: no result");
        return NULL;
    }
    json_t *doc = json_object(), *chans = json_object();
    int bad = doc == NULL || chans == NULL;
    bad |= set(doc, "kind", gb_json_text(r->frequency ? "frequency" : "order"));
    bad |= set(doc, "rpm", gb_json_doubles(r->rpm, r->n_rpm));
    bad |= set(doc, axis_key(r), gb_json_doubles(r->axis, r->n_axis));
    bad |= set(doc, "amplitude", gb_json_text("peak"));
    bad |= set(doc, "averaging", gb_json_text("power"));
    bad |= set(doc, "window", gb_json_text("hann"));
    bad |= set(doc, "frames_per_bin", sizes(r->frames_per_bin, r->n_rpm));
    bad |= set(doc, "rpm_step", json_real(r->rpm_step));
    bad |= set(doc, "overlap", json_real(r->overlap));
    bad |= set(doc, "frame_samples", json_integer((json_int_t)r->frame_len));
    bad |= set(doc, "hop_samples", json_integer((json_int_t)r->hop));
    bad |= set(doc, "frames", json_integer((json_int_t)r->n_frames));
    if (r->frequency) {
        bad |= set(doc, "sample_rate_hz", json_real(r->fs));
        bad |= set(doc, "resolution_hz", json_real(r->fs / (double)r->frame_len));
    } else {
        bad |= set(doc, "samples_per_rev", json_integer((json_int_t)r->samples_per_rev));
        bad |= set(doc, "window_revolutions", json_integer((json_int_t)r->window_revs));
        bad |= set(doc, "resolution_orders", json_real(1.0 / (double)r->window_revs));
        bad |= set(doc, "revolutions", json_integer((json_int_t)r->revolutions));
    }
    if (tach != NULL)
        bad |= set(doc, "tach", gb_json_text(tach));
    bad |= set(doc, "first_edge_s", json_real(r->first_edge_s));
    bad |= set(doc, "last_edge_s", json_real(r->last_edge_s));
    bad |= set(doc, "min_rpm", json_real(r->min_rpm));
    bad |= set(doc, "max_rpm", json_real(r->max_rpm));
    for (size_t c = 0; !bad && c < r->n_channels; c++) {
        json_t *ch = json_object(), *rows = json_array();
        bad |= ch == NULL || rows == NULL;
        for (size_t b = 0; !bad && b < r->n_rpm; b++) {
            json_t *row = gb_json_doubles(r->channels[c].amplitude + b * r->n_axis, r->n_axis);
            bad |= row == NULL || json_array_append_new(rows, row) != 0;
        }
        if (!bad) {
            bad |= set(ch, "unit", gb_json_text(r->channels[c].unit));
            bad |= set(ch, "amplitude", rows);
            bad |= set(chans, r->channels[c].name, ch);
        } else {
            json_decref(ch);
            json_decref(rows);
        }
    }
    if (bad || set(doc, "channels", chans) != 0) {
        if (!bad)
            chans = NULL;
        json_decref(doc);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    return doc;
}

static int ends_with(const char *s, const char *ext)
{
    size_t n = strlen(s), m = strlen(ext);
    return n >= m && strcasecmp(s + n - m, ext) == 0;
}

static int write_csv(const gb_ordermap_result *r, const char *path)
{
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL)
        return gb_error_code();
    FILE *s = gb_atomic_stream(f);
    /* the CLI runs in the C locale: %.17g writes a point and round-trips */
    fprintf(s, "# amplitude: single-sided peak, Hann window, power average per speed bin\n");
    fprintf(s, "rpm,%s,frames", axis_key(r));
    for (size_t c = 0; c < r->n_channels; c++)
        fprintf(s, ",%s", r->channels[c].name);
    fputc('\n', s);
    for (size_t b = 0; b < r->n_rpm; b++) {
        for (size_t j = 0; j < r->n_axis; j++) {
            fprintf(s, "%.17g,%.17g,%zu", r->rpm[b], r->axis[j], r->frames_per_bin[b]);
            for (size_t c = 0; c < r->n_channels; c++)
                fprintf(s, ",%.17g", r->channels[c].amplitude[b * r->n_axis + j]);
            fputc('\n', s);
        }
    }
    return gb_atomic_commit(f);
}

static int write_h5(const gb_ordermap_result *r, const char *path, const char *tach)
{
    gb_recording *rec = gb_recording_create();
    if (rec == NULL)
        return gb_error_code();
    double *frames = malloc((r->n_rpm > 0 ? r->n_rpm : 1) * sizeof *frames);
    int rc = frames == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    for (size_t b = 0; rc == GB_OK && b < r->n_rpm; b++)
        frames[b] = (double)r->frames_per_bin[b];
    for (size_t c = 0; rc == GB_OK && c < r->n_channels; c++)
        rc = gb_recording_add(rec, r->channels[c].name, r->channels[c].unit, 1.0, r->channels[c].amplitude,
                              r->n_rpm * r->n_axis);
    if (rc == GB_OK && gb_recording_find(rec, "rpm") < 0)
        rc = gb_recording_add(rec, "rpm", "rpm", 1.0, r->rpm, r->n_rpm);
    if (rc == GB_OK && gb_recording_find(rec, axis_key(r)) < 0)
        rc = gb_recording_add(rec, axis_key(r), r->frequency ? "Hz" : "", 1.0, r->axis, r->n_axis);
    if (rc == GB_OK && gb_recording_find(rec, "frames_per_bin") < 0)
        rc = gb_recording_add(rec, "frames_per_bin", "", 1.0, frames, r->n_rpm);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, "domain", r->frequency ? "frequencymap" : "ordermap");
    if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "n_rpm", (double)r->n_rpm);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "n_axis", (double)r->n_axis);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, "amplitude", "peak");
    if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, "averaging", "power");
    if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, "window", "hann");
    if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "rpm_step", r->rpm_step);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "overlap", r->overlap);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "frame_samples", (double)r->frame_len);
    if (rc == GB_OK && !r->frequency) {
        rc = gb_recording_set_meta_number(rec, "samples_per_rev", (double)r->samples_per_rev);
        if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "window_revolutions", (double)r->window_revs);
        if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, "revolutions", (double)r->revolutions);
    }
    if (rc == GB_OK && r->frequency)
        rc = gb_recording_set_meta_number(rec, "sample_rate_hz", r->fs);
    if (rc == GB_OK && tach != NULL)
        rc = gb_recording_set_meta_string(rec, "reference_tach", tach);
    if (rc == GB_OK) {
        gb_write_options wo = { .format = GB_FORMAT_HDF5, .deflate_level = -1 };
        rc = gb_recording_write(rec, path, &wo);
    }
    free(frames);
    gb_recording_destroy(rec);
    return rc;
}

/* ---- the page -------------------------------------------------------------------- */
/* the map as RGBA, one column per line, one row per rpm step from the top (fast rpm)
 * down; rows of empty bins transparent */
static unsigned char *map_pixels(const gb_ordermap_result *r, const double *amp, size_t *rows_out,
                                 double *amax_out)
{
    const double lo = r->rpm[0], hi = r->rpm[r->n_rpm - 1];
    size_t rows = (size_t)floor((hi - lo) / r->rpm_step + 0.5) + 1;
    if (rows > 2048)
        rows = 2048;
    const size_t cols = r->n_axis;
    unsigned char *px = gbr_calloc(rows * cols, 4);
    if (px == NULL)
        return NULL;
    double amax = 0.0;
    for (size_t i = 0; i < r->n_rpm * cols; i++)
        amax = fmax(amax, amp[i]);
    for (size_t b = 0; b < r->n_rpm; b++) {
        size_t row = rows == 1 ? 0 : (size_t)floor((r->rpm[b] - lo) / (hi - lo) * (double)(rows - 1) + 0.5);
        unsigned char *p = px + (rows - 1 - row) * cols * 4;
        for (size_t j = 0; j < cols; j++) {
            double a = amp[b * cols + j];
            double db = amax > 0.0 && a > 0.0 ? 20.0 * log10(a / amax) : -DB_RANGE;
            gbr_viridis((db + DB_RANGE) / DB_RANGE, p + 4 * j);
            p[4 * j + 3] = 255;
        }
    }
    *rows_out = rows;
    *amax_out = amax;
    return px;
}

/* order lines: vertical at whole orders 1..10 on an order map; f = k rpm / 60 for
 * k = 1..10 on a frequency map (straight lines through the origin, clipped) */
static void order_lines(gb_buf *b, const gb_ordermap_result *r, const gbr_frame *f)
{
    const char *style = "stroke=\"#fff\" stroke-opacity=\"0.7\" stroke-dasharray=\"4 4\" stroke-width=\"1\"";
    char k_label[16];
    for (int k = 1; k <= 10; k++) {
        snprintf(k_label, sizeof k_label, "%d", k);
        if (!r->frequency) {
            if (k <= f->lo_x || k >= f->hi_x)
                continue;
            gbr_svg_line(b, gbr_frame_x(f, k), f->y0, gbr_frame_x(f, k), f->y1, style);
            gbr_svg_text(b, gbr_frame_x(f, k), f->y0 - 4, "middle", " fill=\"#333\"", k_label);
        } else {
            /* from the bottom's speed to the top's, clipped to the frequency range */
            double ra = f->lo_y, rb = f->hi_y;
            double fa = k * ra / 60.0, fb = k * rb / 60.0;
            if (fa >= f->hi_x)
                continue;
            if (fb > f->hi_x) {
                rb = 60.0 * f->hi_x / k;
                fb = f->hi_x;
            }
            gbr_svg_line(b, gbr_frame_x(f, fa), gbr_frame_y(f, ra), gbr_frame_x(f, fb), gbr_frame_y(f, rb), style);
            gbr_svg_text(b, gbr_frame_x(f, fb), gbr_frame_y(f, rb) - 4, "middle", " fill=\"#333\"", k_label);
        }
    }
}

static int map_svg(const gb_ordermap_result *r, size_t c, gb_buf *b)
{
    size_t rows;
    double amax;
    unsigned char *pix = map_pixels(r, r->channels[c].amplitude, &rows, &amax);
    if (pix == NULL)
        return gb_error_code();
    gb_buf uri = GB_BUF_INIT;
    int rc = gbr_png_data_uri(pix, r->n_axis, rows, &uri);
    free(pix);
    const double dx = r->n_axis > 1 ? r->axis[1] - r->axis[0] : 1.0;
    gbr_frame f = { 80.0, 840.0, 30.0, 410.0, r->axis[0] - 0.5 * dx, r->axis[r->n_axis - 1] + 0.5 * dx,
                r->rpm[0] - 0.5 * r->rpm_step, r->rpm[r->n_rpm - 1] + 0.5 * r->rpm_step };
    if (rc == GB_OK) {
        gb_buf_append(b, "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 960 460\" class=\"gb-chart\" "
                         "role=\"img\" aria-label=\"");
        gb_buf_append_html(b, r->channels[c].name);
        gb_buf_append(b, "\">");
        gbr_svg_image(b, f.x0, f.y0, f.x1 - f.x0, f.y1 - f.y0, uri.data, NULL);
        order_lines(b, r, &f);
        rc = gbr_frame_axes(b, &f, 8, r->frequency ? "Hz" : NULL, r->frequency ? "frequency" : "order", 38, 6,
                            "rpm", "speed", 18);
    }
    /* the colour bar: from -60 dB (bottom) to 0 dB */
    if (rc == GB_OK) {
        rc = gbr_db_colour_bar(b, 870.0, 16.0, f.y0, f.y1, DB_RANGE, amax, r->channels[c].unit, 952.0);
    }
    if (rc == GB_OK) {
        gb_buf_append(b, "</svg>");
        rc = b->status;
    }
    gb_buf_free(&uri);
    return rc;
}

static int page_facts(gb_report *p, const gb_ordermap_result *r, const char *tach)
{
    char v[256], a[40], c[40];
    int rc = GB_OK;
    if (tach != NULL)
        rc = gb_report_fact(p, "reference", tach);
    snprintf(v, sizeof v, "%s to %s rpm in %zu bins of %s rpm", gb_format_number(r->rpm[0], 6, a, sizeof a),
             gb_format_number(r->rpm[r->n_rpm - 1], 6, c, sizeof c), r->n_rpm,
             gb_format_number(r->rpm_step, 4, (char[40]){ 0 }, 40));
    if (rc == GB_OK)
        rc = gb_report_fact(p, "speed", v);
    if (r->frequency)
        snprintf(v, sizeof v, "frames of %zu samples at %s Hz (resolution %s Hz), Hann, %g %% overlap",
                 r->frame_len, gb_format_number(r->fs, 6, a, sizeof a),
                 gb_format_number(r->fs / (double)r->frame_len, 4, c, sizeof c), 100.0 * r->overlap);
    else
        snprintf(v, sizeof v, "frames of %zu revolutions (resolution 1/%zu order) of %zu samples each, Hann, "
                              "%g %% overlap, over %zu revolutions", r->window_revs, r->window_revs,
                 r->samples_per_rev, 100.0 * r->overlap, r->revolutions);
    if (rc == GB_OK)
        rc = gb_report_fact(p, "frames", v);
    if (rc == GB_OK)
        rc = gb_report_fact(p, "amplitude", "single-sided peak in the channel's unit, the frames of a speed bin "
                                            "power averaged; colours in dB re the channel's largest value");
    return rc;
}

int gb_ordermap_write_html(const gb_ordermap_result *r, const char *path, const char *tach, const char *title,
                           const char *tool_version, const char *date)
{
    if (r == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "order map page: NULL argument");
    if (r->n_rpm == 0 || r->n_axis == 0)
        return gb_error_set(GB_EINVAL, "order map page: an empty map");
    gb_report *p = gb_report_create(title != NULL ? title : (r->frequency ? "rpm-frequency map" : "rpm-order map"));
    if (p == NULL)
        return gb_error_code();
    int rc = gb_report_set_footer(p, tool_version, date);
    if (rc == GB_OK)
        rc = page_facts(p, r, tach);
    for (size_t c = 0; rc == GB_OK && c < r->n_channels; c++) {
        char id[64], cap[512];
        snprintf(id, sizeof id, "map-%zu", c + 1);
        if ((rc = gb_report_section(p, id, r->channels[c].name)) != GB_OK)
            break;
        gb_buf svg = GB_BUF_INIT;
        rc = map_svg(r, c, &svg);
        snprintf(cap, sizeof cap, "%s: %s map of '%s'; dashed lines: %s.", r->channels[c].name,
                 r->frequency ? "rpm-frequency" : "rpm-order", r->channels[c].name,
                 r->frequency ? "orders 1 to 10 (f = k rpm / 60)" : "whole orders 1 to 10");
        snprintf(id, sizeof id, "map-%zu-figure", c + 1);
        if (rc == GB_OK)
            rc = gbr_report_add_svg(p, id, svg.data, cap);
        gb_buf_free(&svg);
    }
    if (rc == GB_OK)
        rc = gb_report_write(p, path);
    gb_report_destroy(p);
    return rc;
}

int gb_ordermap_write(const gb_ordermap_result *r, const char *path, const char *tach, const char *title,
                      const char *tool_version, const char *date)
{
    if (r == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "order map: NULL argument");
    if (ends_with(path, ".html") || ends_with(path, ".htm"))
        return gb_ordermap_write_html(r, path, tach, title, tool_version, date);
    if (ends_with(path, ".csv"))
        return write_csv(r, path);
    if (ends_with(path, ".json")) {
        json_t *doc = gb_ordermap_json(r, tach);
        if (doc == NULL)
            return gb_error_code();
        int rc = gb_json_write_file(doc, path);
        json_decref(doc);
        return rc;
    }
    return write_h5(r, path, tach);
}
