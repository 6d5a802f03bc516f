/* The Campbell diagram over a bench run-up (docs/campbell.md "The bench map underneath"):
 * the rpm-frequency map of the recording (src/chain/ordermap_run.c) as the colour image
 * under the model's modes and order lines (src/model/campbell.c), and the bench's
 * resonance speed beside each crossing: the largest amplitude of the map along the
 * order line near the crossing speed. Composition only: the map and the modes are
 * computed below; this file finds the peaks and writes the documents and the page. */
#include "gearbench/campbell_bench.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/report.h"
#include "gearbench/results.h"
#include "gearbench/version.h"
#include "campbell_figure.h"
#include "report_internal.h"
#include "svg_map.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define DB_RANGE 60.0   /* the colour scale: 0 to -60 dB re the largest amplitude shown */

void gb_campbell_bench_options_init(gb_campbell_bench_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    gb_ordermap_run_options_init(&opt->map);
    opt->map.frequency = 1;
    opt->min_sweep = 0.05;
    opt->peak_window = 0.15;
}

void gb_campbell_bench_destroy(gb_campbell_bench *b)
{
    if (b == NULL)
        return;
    if (!b->map_borrowed)
        gb_ordermap_result_destroy(b->map);
    free(b->source);
    free(b->tach);
    free(b->peaks);
    free(b);
}

gb_campbell_bench *gb_campbell_bench_run(const char *path, const gb_read_options *ropt,
                                         const gb_campbell_bench_options *opt)
{
    if (path == NULL || opt == NULL || opt->map.chain.tach == NULL) {
        gb_error_set(GB_EINVAL, "campbell: NULL recording, options or tach");
        return NULL;
    }
    if (!(opt->min_sweep >= 0.0 && opt->min_sweep < 10.0)) {
        gb_error_set(GB_EINVAL, "campbell: the least speed sweep %g is not in [0, 10)", opt->min_sweep);
        return NULL;
    }
    if (!(opt->peak_window > 0.0 && opt->peak_window < 1.0)) {
        gb_error_set(GB_EINVAL, "campbell: the peak window %g is not in (0, 1)", opt->peak_window);
        return NULL;
    }
    gb_ordermap_run_options mo = opt->map;
    mo.frequency = 1;
    gb_ordermap_result *r = gb_ordermap_run_file(path, ropt, &mo);
    if (r == NULL)
        return NULL;
    if (r->n_rpm < 3 || r->max_rpm - r->min_rpm < opt->min_sweep * r->mean_rpm) {
        gb_error_set(GB_EDATA,
                     "bench map: '%s' is not a run-up: the speed of tach '%s' stays within %.6g to %.6g rpm "
                     "(mean %.6g rpm, %zu speed bin%s of %g rpm) over its analysed revolutions; the bench map "
                     "needs the speed to sweep at least %g %% of its mean (a run-up or a coast-down)",
                     path, opt->map.chain.tach, r->min_rpm, r->max_rpm, r->mean_rpm, r->n_rpm,
                     r->n_rpm == 1 ? "" : "s", r->rpm_step, 100.0 * opt->min_sweep);
        gb_ordermap_result_destroy(r);
        return NULL;
    }
    gb_campbell_bench *b = calloc(1, sizeof *b);
    if (b == NULL || (b->source = strdup(path)) == NULL || (b->tach = strdup(opt->map.chain.tach)) == NULL) {
        gb_campbell_bench_destroy(b);
        gb_ordermap_result_destroy(r);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    b->map = r;
    b->peak_window = opt->peak_window;
    return b;
}

gb_campbell_bench *gbr_campbell_bench_borrow(const gb_ordermap_result *map, const char *source,
                                             const char *tach, double peak_window)
{
    if (map == NULL || source == NULL || tach == NULL || !map->frequency || map->n_rpm == 0 ||
        map->n_axis < 2) {
        gb_error_set(GB_EINVAL, "campbell: no bench map (NULL, not a frequency map, or empty)");
        return NULL;
    }
    if (!(peak_window > 0.0 && peak_window < 1.0)) {
        gb_error_set(GB_EINVAL, "campbell: the peak window %g is not in (0, 1)", peak_window);
        return NULL;
    }
    gb_campbell_bench *b = calloc(1, sizeof *b);
    if (b == NULL || (b->source = strdup(source)) == NULL || (b->tach = strdup(tach)) == NULL) {
        gb_campbell_bench_destroy(b);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    b->map = (gb_ordermap_result *)map;   /* read only: the peaks and the drawing */
    b->map_borrowed = 1;
    b->peak_window = peak_window;
    return b;
}

void gb_campbell_bench_range(const gb_campbell_bench *b, double *rpm_lo, double *rpm_hi)
{
    const int ok = b != NULL && b->map != NULL && b->map->n_rpm > 0;
    if (rpm_lo != NULL)
        *rpm_lo = ok ? b->map->rpm[0] : NAN;
    if (rpm_hi != NULL)
        *rpm_hi = ok ? b->map->rpm[b->map->n_rpm - 1] : NAN;
}

/* The map's amplitude along the order line at bin b, free of the picket fence: the
 * power of the lines within LINES_AROUND of f = order rpm_b / 60 divided by the Hann
 * window's noise bandwidth (1.5 lines: a sine of peak amplitude A gives sum a_j^2 =
 * 1.5 A^2 over its lines wherever it falls between them; the main lobe is +-2 lines, the
 * frame's speed change smears it a little further). The larger of the two bracketing
 * lines alone would read up to 15 % (1.4 dB) low between lines: more than a resonance
 * changes over a few speed bins near its top. NAN when f is beyond the axis. */
#define LINES_AROUND 3
#define HANN_ENBW 1.5
static double along_line(const gb_ordermap_result *r, const double *amp, size_t b, double order)
{
    const double df = r->n_axis > 1 ? r->axis[1] - r->axis[0] : 1.0;
    const double f = order * r->rpm[b] / 60.0, x = f / df;
    if (!(x >= 0.0) || x > (double)(r->n_axis - 1))
        return NAN;
    const double lo = ceil(x - LINES_AROUND), hi = floor(x + LINES_AROUND);
    double p = 0.0;
    for (double j = lo < 0.0 ? 0.0 : lo; j <= hi && j < (double)r->n_axis; j += 1.0) {
        double a = amp[b * r->n_axis + (size_t)j];
        p += a * a;
    }
    return sqrt(p / HANN_ENBW);
}

int gb_campbell_bench_peaks(gb_campbell_bench *b, const gb_campbell *c)
{
    if (b == NULL || c == NULL || b->map == NULL)
        return gb_error_set(GB_EINVAL, "campbell: NULL bench map or diagram");
    const gb_ordermap_result *r = b->map;
    const size_t n = c->n_crossings * r->n_channels;
    gb_campbell_bench_peak *p = calloc(n > 0 ? n : 1, sizeof *p);
    if (p == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        const double order = c->lines[x->line].order;
        const double lo = x->rpm * (1.0 - b->peak_window), hi = x->rpm * (1.0 + b->peak_window);
        for (size_t ch = 0; ch < r->n_channels; ch++) {
            gb_campbell_bench_peak *q = &p[k * r->n_channels + ch];
            q->crossing = k;
            q->channel = ch;
            q->rpm = q->frequency_hz = q->amplitude = q->rpm_lo = q->rpm_hi = q->prominence_db = NAN;
            size_t first = 0, last = 0, best = 0, count = 0;
            double amax = -1.0, a_first = NAN, a_last = NAN;
            for (size_t bin = 0; bin < r->n_rpm; bin++) {
                if (r->rpm[bin] < lo || r->rpm[bin] > hi)
                    continue;
                double a = along_line(r, r->channels[ch].amplitude, bin, order);
                if (!isfinite(a))
                    continue;
                if (count++ == 0) {
                    first = bin;
                    a_first = a;
                }
                last = bin;
                a_last = a;
                if (a > amax) {
                    amax = a;
                    best = bin;
                }
            }
            if (count == 0)
                continue;
            q->found = 1;
            q->prominence_db = 20.0 * log10(amax / fmax(a_first, a_last));
            q->local_maximum = count >= 3 && best != first && best != last &&
                               q->prominence_db >= GB_CAMPBELL_MIN_PROMINENCE_DB;
            q->rpm = r->rpm[best];
            q->frequency_hz = order * r->rpm[best] / 60.0;
            q->amplitude = amax;
            q->rpm_lo = r->rpm[first];
            q->rpm_hi = r->rpm[last];
        }
    }
    free(b->peaks);
    b->peaks = p;
    b->n_peaks = n;
    return GB_OK;
}

/* ---- documents ------------------------------------------------------------------------ */
static json_t *num(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

static int set(json_t *o, const char *key, json_t *v)
{
    return v == NULL || gb_json_set(o, key, v) != 0 ? -1 : 0;
}

static json_t *peak_json(const gb_campbell *c, const gb_campbell_bench *b, const gb_campbell_bench_peak *q)
{
    const gb_ordermap_channel *ch = &b->map->channels[q->channel];
    json_t *o = json_object(), *win = json_array();
    int bad = o == NULL || win == NULL;
    if (!bad)
        bad |= json_array_append_new(win, num(q->rpm_lo)) || json_array_append_new(win, num(q->rpm_hi));
    bad |= set(o, "channel", gb_json_text(ch->name));
    bad |= set(o, "found", json_boolean(q->found));
    bad |= set(o, "local_maximum", json_boolean(q->local_maximum));
    bad |= set(o, "prominence_db", num(q->prominence_db));
    bad |= set(o, "rpm", num(q->rpm));
    bad |= set(o, "frequency_hz", num(q->frequency_hz));
    bad |= set(o, "amplitude", num(q->amplitude));
    bad |= set(o, "unit", gb_json_text(ch->unit != NULL ? ch->unit : ""));
    bad |= set(o, "rpm_difference", num(q->rpm - c->crossings[q->crossing].rpm));
    if (bad) {
        json_decref(o);
        json_decref(win);
        return NULL;
    }
    bad |= set(o, "window_rpm", win);
    return bad ? NULL : o;
}

json_t *gb_campbell_bench_json(const gb_campbell *c, const gb_campbell_bench *b)
{
    if (c == NULL || b == NULL || b->map == NULL) {
        gb_error_set(GB_EINVAL, "campbell: NULL diagram or bench map");
        return NULL;
    }
    const gb_ordermap_result *r = b->map;
    json_t *doc = gb_campbell_json(c), *bench = json_object(), *chans = json_array();
    int bad = doc == NULL || bench == NULL || chans == NULL;
    for (size_t i = 0; !bad && i < r->n_channels; i++) {
        json_t *o = json_object();
        bad |= o == NULL || json_array_append_new(chans, o) != 0;
        bad |= set(o, "name", gb_json_text(r->channels[i].name));
        bad |= set(o, "unit", gb_json_text(r->channels[i].unit != NULL ? r->channels[i].unit : ""));
    }
    bad |= set(bench, "source", gb_json_text(b->source));
    bad |= set(bench, "tach", gb_json_text(b->tach));
    bad |= set(bench, "kind", gb_json_text("frequency"));
    bad |= set(bench, "channels", chans);
    chans = NULL;
    bad |= set(bench, "rpm", gb_json_doubles(r->rpm, r->n_rpm));
    bad |= set(bench, "rpm_step", json_real(r->rpm_step));
    bad |= set(bench, "resolution_hz", json_real(r->fs / (double)r->frame_len));
    bad |= set(bench, "sample_rate_hz", json_real(r->fs));
    bad |= set(bench, "frames", json_integer((json_int_t)r->n_frames));
    bad |= set(bench, "min_rpm", json_real(r->min_rpm));
    bad |= set(bench, "max_rpm", json_real(r->max_rpm));
    bad |= set(bench, "peak_window", json_real(b->peak_window));
    json_t *xs = bad ? NULL : json_object_get(doc, "crossings");
    bad |= xs == NULL || json_array_size(xs) != c->n_crossings ||
           (c->n_crossings > 0 && b->n_peaks != c->n_crossings * r->n_channels);
    for (size_t k = 0; !bad && k < c->n_crossings; k++) {
        json_t *list = json_array();
        bad |= list == NULL || set(json_array_get(xs, k), "bench", list) != 0;
        for (size_t ch = 0; !bad && ch < r->n_channels; ch++) {
            json_t *o = peak_json(c, b, &b->peaks[k * r->n_channels + ch]);
            bad |= o == NULL || json_array_append_new(list, o) != 0;
        }
    }
    if (!bad)
        bad |= set(doc, "bench", bench);
    else
        json_decref(bench);
    json_decref(chans);
    if (bad) {
        json_decref(doc);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    return doc;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

static int write_csv(const gb_campbell *c, const gb_campbell_bench *b, const char *path)
{
    const gb_ordermap_result *r = b->map;
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL)
        return gb_error_code();
    FILE *fp = gb_atomic_stream(f);
    fprintf(fp, "# bench map: rpm-frequency map of '%s' against tach '%s', %zu speed bins of %.17g rpm from "
                "%.17g to %.17g rpm, resolution %.17g Hz at %.17g Hz\n",
            b->source, b->tach, r->n_rpm, r->rpm_step, r->rpm[0], r->rpm[r->n_rpm - 1],
            r->fs / (double)r->frame_len, r->fs);
    fprintf(fp, "# bench_rpm: the bin of the largest map amplitude along the order line within %.17g of the "
                "crossing speed\n", b->peak_window);
    fputs("order,harmonic,mode,dof,rpm,frequency_hz,damping_ratio,torque_Nm,channel,bench_found,"
          "bench_local_maximum,bench_rpm,bench_frequency_hz,bench_amplitude,bench_prominence_db\n", fp);
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        for (size_t ch = 0; ch < r->n_channels; ch++) {
            const gb_campbell_bench_peak *q = &b->peaks[k * r->n_channels + ch];
            fprintf(fp, "%.17g,%d,%zu,%s,%.17g,%.17g,%.17g,%.17g,%s,%d,%d,%.17g,%.17g,%.17g,%.17g\n",
                    c->lines[x->line].order, c->lines[x->line].harmonic, x->mode + 1, x->dof, x->rpm,
                    x->frequency_hz, x->damping_ratio, x->torque_Nm, r->channels[ch].name, q->found,
                    q->local_maximum, q->rpm, q->frequency_hz, q->amplitude, q->prominence_db);
        }
    }
    return gb_atomic_commit(f);
}

/* ---- the page ------------------------------------------------------------------------- */
/* the frequency axis' top: the highest order line at the top speed (as the model's
 * page), at least the lowest mode, at most the map's last line */
static double top_frequency(const gb_campbell *c, const gb_ordermap_result *r)
{
    double top = 0.0, rmax = c->rpm[c->n_speeds - 1];
    for (size_t l = 0; l < c->n_lines; l++)
        top = fmax(top, c->lines[l].order * rmax / 60.0);
    for (size_t i = 0; i < c->n_speeds; i++)
        top = fmax(top, c->frequency_hz[i * c->n_modes]);
    top *= 1.05;
    return fmin(top, r->axis[r->n_axis - 1]);
}

/* The map of one channel as RGBA under the box: one column per speed step over the
 * diagram's range (columns without a bin transparent), one row per frequency line
 * from the top down; dB re the largest amplitude shown at or above f_scale (Hz), the
 * lines below it clipped at 0 dB: a force's static mean (a model's bearing force, the
 * check-3 map of a validation) would otherwise push every order line 30 dB down. */
static unsigned char *pixels(const gb_ordermap_result *r, size_t ch, const gbr_frame *f, double f_scale,
                             size_t *cols_out, size_t *rows_out, double *amax_out)
{
    const double df = r->axis[1] - r->axis[0];
    size_t rows = (size_t)floor(f->hi_y / df) + 1, cols = (size_t)ceil((f->hi_x - f->lo_x) / r->rpm_step);
    rows = rows > r->n_axis ? r->n_axis : rows;
    cols = cols < 1 ? 1 : (cols > 4096 ? 4096 : cols);
    const double *amp = r->channels[ch].amplitude;
    unsigned char *p = gbr_calloc(rows * cols, 4);
    size_t *bin = gbr_malloc(cols * sizeof *bin);
    if (p == NULL || bin == NULL) {
        free(p);
        free(bin);
        return NULL;
    }
    /* column i spans [lo + i w, lo + (i + 1) w); it shows the bin whose centre it holds */
    const double w = (f->hi_x - f->lo_x) / (double)cols;
    for (size_t i = 0; i < cols; i++)
        bin[i] = SIZE_MAX;
    for (size_t b = 0; b < r->n_rpm; b++) {
        double a0 = (r->rpm[b] - 0.5 * r->rpm_step - f->lo_x) / w, a1 = (r->rpm[b] + 0.5 * r->rpm_step - f->lo_x) / w;
        for (double i = floor(fmax(a0, 0.0)); i < a1 && i < (double)cols; i += 1.0)
            bin[(size_t)i] = b;
    }
    double amax = 0.0;
    for (size_t i = 0; i < cols; i++)
        for (size_t j = 0; bin[i] != SIZE_MAX && j < rows; j++)
            if (r->axis[j] >= f_scale)
                amax = fmax(amax, amp[bin[i] * r->n_axis + j]);
    for (size_t i = 0; i < cols; i++) {
        if (bin[i] == SIZE_MAX)
            continue;
        for (size_t j = 0; j < rows; j++) {
            double a = amp[bin[i] * r->n_axis + j];
            double db = amax > 0.0 && a > 0.0 ? 20.0 * log10(a / amax) : -DB_RANGE;
            unsigned char *q = p + ((rows - 1 - j) * cols + i) * 4;
            gbr_viridis((db + DB_RANGE) / DB_RANGE, q);
            q[3] = 255;
        }
    }
    free(bin);
    *cols_out = cols;
    *rows_out = rows;
    *amax_out = amax;
    return p;
}

static const char *const MODE_COLOURS[] = { "#ff5a5a", "#ffa53c", "#ff7de0", "#7ad7ff", "#ffffff", "#c0ff7a" };

/* the modes (solid), the order lines (dashed) and the crossings (circles), the bench
 * peaks (diamonds), inside the clip */
static void overlay(gb_buf *b, const gb_campbell *c, const gb_campbell_bench *bench, size_t ch, const gbr_frame *f)
{
    const size_t ns = c->n_speeds, nm = c->n_modes;
    size_t colour = 0;
    for (size_t j = 0; j < nm; j++) {
        if (c->frequency_hz[j] > f->hi_y && c->frequency_hz[(ns - 1) * nm + j] > f->hi_y)
            continue;
        const char *col = MODE_COLOURS[colour++ % 6];
        gb_buf_append(b, "<polyline fill=\"none\" stroke-width=\"2\"");
        gb_buf_printf(b, " stroke=\"%s\" points=\"", col);
        for (size_t i = 0; i < ns; i++) {
            gbr_coord(b, gbr_frame_x(f, c->rpm[i]));
            gb_buf_append(b, ",");
            gbr_coord(b, gbr_frame_y(f, c->frequency_hz[i * nm + j]));
            gb_buf_append(b, i + 1 < ns ? " " : "");
        }
        gb_buf_append(b, "\"/>");
        char lab[48], extra[48];
        snprintf(lab, sizeof lab, "mode %zu (%s)", j + 1, c->dof[j]);
        snprintf(extra, sizeof extra, " fill=\"%s\"", col);
        if (c->frequency_hz[j] <= f->hi_y)
            gbr_svg_text(b, f->x0 + 6, gbr_frame_y(f, c->frequency_hz[j]) - 5, "start", extra, lab);
    }
    for (size_t l = 0; l < c->n_lines; l++) {
        const double k = c->lines[l].order;
        double ra = f->lo_x, rb = f->hi_x, fb = k * rb / 60.0;
        if (k * ra / 60.0 >= f->hi_y)
            continue;
        if (fb > f->hi_y) {
            rb = 60.0 * f->hi_y / k;
            fb = f->hi_y;
        }
        gbr_svg_line(b, gbr_frame_x(f, ra), gbr_frame_y(f, k * ra / 60.0), gbr_frame_x(f, rb), gbr_frame_y(f, fb),
             c->lines[l].harmonic > 0 ? "stroke=\"#fff\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\""
                                      : "stroke=\"#fff\" stroke-width=\"1.5\" stroke-dasharray=\"2 3\"");
        char lab[48], o[32];
        gb_format_number(k, 6, o, sizeof o);
        if (c->lines[l].harmonic > 0)
            snprintf(lab, sizeof lab, "%d Zw (%s)", c->lines[l].harmonic, o);
        else
            snprintf(lab, sizeof lab, "%s", o);
        gbr_svg_text(b, gbr_frame_x(f, rb) - 4, gbr_frame_y(f, fb) + (rb < f->hi_x ? 14 : -4), "end", " fill=\"#fff\"", lab);
    }
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        if (x->frequency_hz > f->hi_y)
            continue;
        gb_buf_append(b, "<circle r=\"6\" fill=\"none\" stroke=\"#000\" stroke-width=\"3\"");
        gbr_attr(b, "cx", gbr_frame_x(f, x->rpm));
        gbr_attr(b, "cy", gbr_frame_y(f, x->frequency_hz));
        gb_buf_append(b, "/><circle r=\"6\" fill=\"none\" stroke=\"#fff\" stroke-width=\"1.5\"");
        gbr_attr(b, "cx", gbr_frame_x(f, x->rpm));
        gbr_attr(b, "cy", gbr_frame_y(f, x->frequency_hz));
        gb_buf_append(b, "/>");
        const gb_campbell_bench_peak *q = &bench->peaks[k * bench->map->n_channels + ch];
        if (!q->found || q->frequency_hz > f->hi_y)
            continue;
        double cx = gbr_frame_x(f, q->rpm), cy = gbr_frame_y(f, q->frequency_hz);
        /* a resonance red; a value without a peak (edge, under 3 dB) grey, dashed */
        gb_buf_append(b, q->local_maximum ? "<path fill=\"none\" stroke=\"#ff3030\" stroke-width=\"2\" d=\"M"
                                          : "<path fill=\"none\" stroke=\"#bbbbbb\" stroke-width=\"1.5\" "
                                            "stroke-dasharray=\"3 2\" d=\"M");
        gbr_coord(b, cx);
        gb_buf_append(b, " ");
        gbr_coord(b, cy - 8);
        gb_buf_append(b, "l8 8l-8 8l-8 -8z\"/>");
    }
}

int gbr_campbell_figure(const gb_campbell *c, const gb_campbell_bench *bench, size_t ch, const char *id,
                        gb_buf *b)
{
    if (c == NULL || bench == NULL || bench->map == NULL || id == NULL || strlen(id) > 48 ||
        ch >= bench->map->n_channels || (c->n_crossings > 0 && bench->n_peaks != c->n_crossings *
                                                                   bench->map->n_channels))
        return gb_error_set(GB_EINVAL, "campbell figure: a NULL argument, a channel out of range or "
                                       "peaks not of this diagram");
    const gb_ordermap_result *r = bench->map;
    gbr_frame f = { 80.0, 840.0, 30.0, 450.0, c->rpm[0], c->rpm[c->n_speeds - 1], 0.0, top_frequency(c, r) };
    size_t cols, rows;
    double amax;
    /* the scale from half the lowest line's frequency at the lowest speed up */
    double lowest = INFINITY;
    for (size_t l = 0; l < c->n_lines; l++)
        lowest = fmin(lowest, c->lines[l].order);
    const double f_scale = isfinite(lowest) ? 0.5 * lowest * f.lo_x / 60.0 : 0.0;
    unsigned char *pix = pixels(r, ch, &f, f_scale, &cols, &rows, &amax);
    if (pix == NULL)
        return gb_error_code();
    gb_buf uri = GB_BUF_INIT;
    int rc = gbr_png_data_uri(pix, cols, rows, &uri);
    free(pix);
    const double df = r->axis[1] - r->axis[0];
    if (rc == GB_OK) {
        gb_buf_printf(b, "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 960 500\" class=\"gb-chart\" "
                         "role=\"img\" aria-label=\"Campbell diagram over the bench map of ");
        gb_buf_append_html(b, r->channels[ch].name);
        gb_buf_printf(b, "\"><defs><clipPath id=\"cb-clip-%s\"><rect", id);
        gbr_attr(b, "x", f.x0);
        gbr_attr(b, "y", f.y0);
        gbr_attr(b, "width", f.x1 - f.x0);
        gbr_attr(b, "height", f.y1 - f.y0);
        gb_buf_printf(b, "/></clipPath></defs><rect fill=\"#440154\"");
        gbr_attr(b, "x", f.x0);
        gbr_attr(b, "y", f.y0);
        gbr_attr(b, "width", f.x1 - f.x0);
        gbr_attr(b, "height", f.y1 - f.y0);
        gb_buf_printf(b, " fill-opacity=\"0.15\"/><g clip-path=\"url(#cb-clip-%s)\">", id);
        /* line j is the row centred on j df: the image spans -df/2 .. (rows - 1/2) df */
        char extra[64];
        snprintf(extra, sizeof extra, " class=\"bench-map\"");
        gbr_svg_image(b, f.x0, gbr_frame_y(&f, ((double)rows - 0.5) * df), f.x1 - f.x0,
              gbr_frame_y(&f, -0.5 * df) - gbr_frame_y(&f, ((double)rows - 0.5) * df), uri.data, extra);
        overlay(b, c, bench, ch, &f);
        gb_buf_append(b, "</g>");
        rc = gbr_frame_axes(b, &f, 8, "rpm", "worm speed", 38, 7, "Hz", "frequency", 18);
    }
    if (rc == GB_OK) {
        rc = gbr_db_colour_bar(b, 870.0, 16.0, f.y0, f.y1, DB_RANGE, amax, r->channels[ch].unit, 952.0);
    }
    if (rc == GB_OK) {
        gb_buf_append(b, "</svg>");
        rc = b->status;
    }
    gb_buf_free(&uri);
    return rc;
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

int gbr_campbell_table(gb_report *rep, const gb_campbell *c, const gb_campbell_bench *bench, const char *id,
                       const char *caption)
{
    if (rep == NULL || c == NULL || bench == NULL || bench->map == NULL ||
        (c->n_crossings > 0 && bench->n_peaks != c->n_crossings * bench->map->n_channels))
        return gb_error_set(GB_EINVAL, "campbell table: a NULL argument or peaks not of this diagram");
    const gb_ordermap_result *r = bench->map;
    static const char *const head[] = { "line", "mode", "DOF", "channel", "model rpm", "bench rpm", "bench - model",
                                        "frequency (Hz)", "bench amplitude", "damping ratio" };
    static const char *const cls[] = { NULL, "num", NULL, NULL, "num", "num", "num", "num", "num", "num" };
    int rc = gb_report_table_begin(rep, id, caption, head, 10);
    for (size_t k = 0; k < c->n_crossings && rc == GB_OK; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        for (size_t ch = 0; ch < r->n_channels && rc == GB_OK; ch++) {
            const gb_campbell_bench_peak *q = &bench->peaks[k * r->n_channels + ch];
            char s[10][96], u[48];
            line_name(&c->lines[x->line], s[0], sizeof s[0]);
            snprintf(s[1], sizeof s[1], "%zu", x->mode + 1);
            snprintf(s[2], sizeof s[2], "%s", x->dof);
            snprintf(s[3], sizeof s[3], "%s", r->channels[ch].name);
            gb_format_number(x->rpm, 7, s[4], sizeof s[4]);
            if (q->found) {
                gb_format_number(q->rpm, 7, s[5], sizeof s[5]);
                if (!q->local_maximum)
                    strcat(s[5], " (no peak)");
                gb_format_number(q->rpm - x->rpm, 4, s[6], sizeof s[6]);
                gb_format_unit(r->channels[ch].unit, u, sizeof u);
                char n[40];
                snprintf(s[8], sizeof s[8], "%s %s", gb_format_number(q->amplitude, 4, n, sizeof n), u);
            } else {
                snprintf(s[5], sizeof s[5], "outside the map");
                snprintf(s[6], sizeof s[6], "-");
                snprintf(s[8], sizeof s[8], "-");
            }
            gb_format_number(x->frequency_hz, 7, s[7], sizeof s[7]);
            gb_format_number(x->damping_ratio, 3, s[9], sizeof s[9]);
            const char *cells[10];
            for (int i = 0; i < 10; i++)
                cells[i] = s[i];
            rc = gb_report_table_row(rep, cells, cls);
        }
    }
    if (rc == GB_OK)
        rc = gb_report_table_end(rep);
    return rc;
}

json_t *gbr_campbell_crossings_json(const gb_campbell *c, const gb_campbell_bench *bench)
{
    json_t *doc = gb_campbell_bench_json(c, bench);
    if (doc == NULL)
        return NULL;
    json_t *x = json_incref(json_object_get(doc, "crossings"));
    json_decref(doc);
    if (x == NULL)
        gb_error_set(GB_ENOMEM, "out of memory");
    return x;
}

static int page(const gb_campbell *c, const gb_campbell_bench *bench, const char *path, const char *tool)
{
    const gb_ordermap_result *r = bench->map;
    gb_report *rep = gb_report_create("gearbench campbell: the model's modes over the bench's run-up");
    if (rep == NULL)
        return gb_error_code();
    char a[64], bb[64], s3[64], buf[512];
    snprintf(buf, sizeof buf, "%s to %s rpm; the bench map of '%s' underneath",
             gb_format_number(c->rpm[0], 6, a, sizeof a), gb_format_number(c->rpm[c->n_speeds - 1], 6, bb, sizeof bb),
             bench->source);
    int rc = gb_report_set_subtitle(rep, buf);
    if (rc == GB_OK)
        rc = gb_report_set_footer(rep, tool, NULL);
    if (rc == GB_OK)
        rc = gb_report_section(rep, "diagram", "Diagram");
    if (rc == GB_OK) {
        snprintf(buf, sizeof buf, "'%s', reference tach '%s' (the worm shaft)", bench->source, bench->tach);
        rc = gb_report_fact(rep, "bench recording", buf);
    }
    if (rc == GB_OK) {
        snprintf(buf, sizeof buf, "rpm-frequency map: %zu speed bins of %s rpm from %s to %s rpm; frames of %zu "
                                  "samples at %s Hz (resolution %s Hz), Hann, %g %% overlap, power averaged",
                 r->n_rpm, gb_format_number(r->rpm_step, 4, a, sizeof a), gb_format_number(r->rpm[0], 6, bb, sizeof bb),
                 gb_format_number(r->rpm[r->n_rpm - 1], 6, s3, sizeof s3), r->frame_len,
                 gb_format_number(r->fs, 6, (char[40]){ 0 }, 40),
                 gb_format_number(r->fs / (double)r->frame_len, 4, (char[40]){ 0 }, 40), 100.0 * r->overlap);
        rc = gb_report_fact(rep, "bench map", buf);
    }
    if (rc == GB_OK) {
        if (c->torque_varies)
            snprintf(buf, sizeof buf, "%s to %s N m along the speed law",
                     gb_format_number(c->torque_Nm[0], 6, a, sizeof a),
                     gb_format_number(c->torque_Nm[c->n_speeds - 1], 6, bb, sizeof bb));
        else
            snprintf(buf, sizeof buf, "%s N m at every speed", gb_format_number(c->torque_Nm[0], 6, a, sizeof a));
        rc = gb_report_fact(rep, "model torque", buf);
    }
    if (rc == GB_OK) {
        snprintf(buf, sizeof buf, "the largest map amplitude along the order line within %g %% of the crossing "
                                  "speed, to the map's speed bin (%s rpm)", 100.0 * bench->peak_window,
                 gb_format_number(r->rpm_step, 4, a, sizeof a));
        rc = gb_report_fact(rep, "bench resonance speed", buf);
    }
    for (size_t ch = 0; rc == GB_OK && ch < r->n_channels; ch++) {
        gb_buf svg = GB_BUF_INIT;
        char id[64], cap[512];
        snprintf(id, sizeof id, "%zu", ch);
        rc = gbr_campbell_figure(c, bench, ch, id, &svg);
        snprintf(id, sizeof id, "campbell-%zu", ch + 1);
        snprintf(cap, sizeof cap, "%s: the bench's rpm-frequency map (colours, dB), the model's natural "
                                  "frequencies (solid), the order lines f = k rpm / 60 (dashed: mesh orders, "
                                  "dotted: orders asked), the model's crossings (circles) and the bench's "
                                  "largest response along the line near each (diamonds: red a resonance, grey dashed "
                                  "no peak in the window).",
                 r->channels[ch].name);
        if (rc == GB_OK)
            rc = gbr_report_add_svg(rep, id, svg.data, cap);
        gb_buf_free(&svg);
    }
    if (rc == GB_OK)
        rc = gb_report_section(rep, "crossings", "Crossings");
    if (rc == GB_OK)
        rc = gbr_campbell_table(rep, c, bench, "crossing-table",
                                "Where an order line meets a mode (model) and the bench's largest response "
                                "along that line near it");
    if (rc == GB_OK)
        rc = gb_report_write(rep, path);
    gb_report_destroy(rep);
    return rc;
}

int gb_campbell_bench_write(const gb_campbell *c, const gb_campbell_bench *b, const char *path,
                            const char *tool_version)
{
    if (c == NULL || b == NULL || b->map == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "campbell: NULL argument");
    if (c->n_crossings > 0 && b->n_peaks != c->n_crossings * b->map->n_channels)
        return gb_error_set(GB_EINVAL, "campbell: the bench peaks are not of this diagram (call "
                                       "gb_campbell_bench_peaks)");
    if (b->map->n_axis < 2 || b->map->n_rpm == 0)
        return gb_error_set(GB_EINVAL, "campbell: an empty bench map");
    if (ends_with(path, ".json")) {
        json_t *doc = gb_campbell_bench_json(c, b);
        if (doc == NULL)
            return gb_error_code();
        int rc = gb_json_write_file(doc, path);
        json_decref(doc);
        return rc;
    }
    if (ends_with(path, ".csv"))
        return write_csv(c, b, path);
    if (ends_with(path, ".html") || ends_with(path, ".htm"))
        return page(c, b, path, tool_version != NULL ? tool_version : "gearbench " GB_VERSION);
    return gb_error_set(GB_EINVAL, "'%s': a Campbell diagram is written as .json, .csv or .html", path);
}
