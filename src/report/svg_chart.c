/* SVG charts for the validation report (docs/validate.md): lines (IAS, TSA overlays as
 * in the paper's Fig. 23, normalised comparisons of Figs. 17-18 and 21-22), grouped
 * bars (Index_TSA per direction, Figs. 15, 16, 20; a second y axis carries the other
 * unit) and stems (order spectra). Output is plain SVG 1.1 with no script, one element
 * per call, deterministic bytes. */
#include "report_internal.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_REFS 16
#define MAX_CATEGORIES 1000
#define FONT "DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif"
#define CHAR_W 0.6   /* average advance of DejaVu Sans, in em: for layout estimates */

typedef struct series {
    char *name;
    double *x;        /* NULL: x[i] = i */
    double *y;
    size_t n;
    gb_series_style st;
    char color[8];
} series;

typedef struct axis_opt {
    char *label;
    double lo, hi, step;   /* NaN = automatic */
    int log;
    gb_tick_format fmt;
    char unit[32];
    int exp;               /* GB_EXPONENT_AUTO or the forced power of ten */
} axis_opt;

typedef struct refmark {
    gb_axis axis;
    double a, b;     /* a line at a, or a band a..b */
    int band;
    char *label;
} refmark;

struct gb_chart {
    gb_chart_kind kind;
    char *title;
    char *subtitle;
    char id[65];
    axis_opt ax[3];
    series *s;
    size_t ns, cap;
    char **cats;
    size_t ncat;
    refmark ref[2 * MAX_REFS];
    size_t nref, nlines, nbands;
    int legend;
    size_t palette_next;
    double mirror;         /* > 0: the right axis shows mirror x the left one */
    double baseline;       /* where bars and stems start; -INFINITY the axis bottom */
};

static const char *const palette[] = {
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"
};
#define PALETTE_N (sizeof palette / sizeof palette[0])

gb_series_style gb_style_palette(size_t i)
{
    gb_series_style st = { 0 };
    st.color = palette[i % PALETTE_N];
    return st;
}

gb_series_style gb_style_experiment(void)
{
    gb_series_style st = { 0 };
    st.color = "#000000";
    st.line_width = 1.5;
    return st;
}

gb_series_style gb_style_model(void)
{
    gb_series_style st = { 0 };
    st.color = "#808080";
    st.dash = GB_DASH_DOTTED;
    st.line_width = 2.0;
    return st;
}

static int valid_color(const char *c)
{
    if (c == NULL || c[0] != '#' || strlen(c) != 7)
        return 0;
    for (int i = 1; i < 7; i++) {
        char h = c[i];
        if (!((h >= '0' && h <= '9') || (h >= 'a' && h <= 'f') || (h >= 'A' && h <= 'F')))
            return 0;
    }
    return 1;
}

/* Replace *dst by a copy of src (NULL or "" clears). */
static int set_text(char **dst, const char *src)
{
    char *copy = NULL;
    if (src != NULL && src[0] != '\0' && (copy = gbr_strdup(src)) == NULL)
        return GB_ENOMEM;
    free(*dst);
    *dst = copy;
    return GB_OK;
}

gb_chart *gb_chart_create(gb_chart_kind kind, const char *title, const char *x_label,
                          const char *y_label)
{
    if ((int)kind < GB_CHART_LINE || kind > GB_CHART_STEMS) {
        gb_error_set(GB_EINVAL, "unknown chart kind %d", (int)kind);
        return NULL;
    }
    gb_chart *c = gbr_calloc(1, sizeof *c);
    if (c == NULL)
        return NULL;
    c->kind = kind;
    c->legend = -1;
    for (int a = 0; a < 3; a++) {
        c->ax[a].lo = NAN;
        c->ax[a].hi = NAN;
        c->ax[a].step = 0;
        c->ax[a].exp = GB_EXPONENT_AUTO;
    }
    if (set_text(&c->title, title) != GB_OK || set_text(&c->ax[GB_AXIS_X].label, x_label) != GB_OK
        || set_text(&c->ax[GB_AXIS_Y].label, y_label) != GB_OK) {
        gb_chart_destroy(c);
        return NULL;
    }
    return c;
}

void gb_chart_destroy(gb_chart *c)
{
    if (c == NULL)
        return;
    for (size_t i = 0; i < c->ns; i++) {
        free(c->s[i].name);
        free(c->s[i].x);
        free(c->s[i].y);
    }
    free(c->s);
    for (size_t i = 0; i < c->ncat; i++)
        free(c->cats[i]);
    free(c->cats);
    for (size_t i = 0; i < c->nref; i++)
        free(c->ref[i].label);
    for (int a = 0; a < 3; a++)
        free(c->ax[a].label);
    free(c->title);
    free(c->subtitle);
    free(c);
}

static int check_chart(const gb_chart *c)
{
    if (c == NULL)
        return gb_error_set(GB_EINVAL, "no chart");
    return GB_OK;
}

static int check_axis(gb_axis axis)
{
    if ((int)axis < GB_AXIS_X || axis > GB_AXIS_Y2)
        return gb_error_set(GB_EINVAL, "unknown axis %d", (int)axis);
    return GB_OK;
}

int gb_chart_set_id(gb_chart *c, const char *id)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    if (!gbr_valid_id(id))
        return gb_error_set(GB_EINVAL, "bad chart id '%s': use 1 to 64 of A-Z a-z 0-9 _ -",
                            id ? id : "(null)");
    strcpy(c->id, id);
    return GB_OK;
}

const char *gb_chart_id(const gb_chart *c)
{
    return c != NULL && c->id[0] != '\0' ? c->id : NULL;
}

size_t gb_chart_series_count(const gb_chart *c)
{
    return c != NULL ? c->ns : 0;
}

int gb_chart_add_series(gb_chart *c, const char *name, const double *x, const double *y,
                        size_t n, const gb_series_style *style)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    const char *what = name ? name : "(unnamed)";
    if (n > 0 && y == NULL)
        return gb_error_set(GB_EINVAL, "series '%s' has no y values", what);
    if (c->kind == GB_CHART_BARS && x != NULL)
        return gb_error_set(GB_EINVAL, "series '%s': bars take no x values (they sit in categories)", what);
    if (c->kind == GB_CHART_BARS && c->ncat > 0 && n != c->ncat)
        return gb_error_set(GB_EINVAL, "series '%s' has %zu values for %zu categories", what, n, c->ncat);
    if (n > ((size_t)-1) / sizeof(double))
        return gb_error_set(GB_ENOMEM, "series '%s' is too long", what);
    gb_series_style st = { 0 };
    if (style != NULL)
        st = *style;
    if (st.color != NULL && !valid_color(st.color))
        return gb_error_set(GB_EINVAL, "series '%s': colour '%s' is not #rrggbb", what, st.color);
    if ((int)st.dash < GB_DASH_SOLID || st.dash > GB_DASH_NONE)
        return gb_error_set(GB_EINVAL, "series '%s': unknown dash %d", what, (int)st.dash);
    if ((int)st.marker < GB_MARKER_NONE || st.marker > GB_MARKER_DIAMOND)
        return gb_error_set(GB_EINVAL, "series '%s': unknown marker %d", what, (int)st.marker);
    if (!(st.line_width >= 0 && st.line_width <= 10))
        return gb_error_set(GB_EINVAL, "series '%s': line width %g is not in (0, 10]", what, st.line_width);
    if (c->ns == c->cap) {
        size_t cap = c->cap ? 2 * c->cap : 4;
        series *s = gbr_realloc(c->s, cap * sizeof *s);
        if (s == NULL)
            return GB_ENOMEM;
        c->s = s;
        c->cap = cap;
    }
    series *s = &c->s[c->ns];
    memset(s, 0, sizeof *s);
    if (name != NULL && name[0] != '\0' && (s->name = gbr_strdup(name)) == NULL)
        return GB_ENOMEM;
    if (n > 0) {
        s->y = gbr_malloc(n * sizeof *s->y);
        if (s->y == NULL || (x != NULL && (s->x = gbr_malloc(n * sizeof *s->x)) == NULL)) {
            free(s->y);
            free(s->name);
            return GB_ENOMEM;
        }
        memcpy(s->y, y, n * sizeof *y);
        if (x != NULL)
            memcpy(s->x, x, n * sizeof *x);
    }
    s->n = n;
    if (st.color == NULL)
        st.color = palette[c->palette_next++ % PALETTE_N];
    memcpy(s->color, st.color, 8);
    st.color = NULL;   /* the copy in s->color is the one used */
    if (st.line_width == 0)
        st.line_width = 1.75;
    s->st = st;
    c->ns++;
    return GB_OK;
}

int gb_chart_set_categories(gb_chart *c, const char *const *labels, size_t n)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    if (labels == NULL || n < 1 || n > MAX_CATEGORIES)
        return gb_error_set(GB_EINVAL, "%zu categories is not in [1, %d]", n, MAX_CATEGORIES);
    if (c->kind == GB_CHART_BARS)
        for (size_t i = 0; i < c->ns; i++)
            if (c->s[i].n != n)
                return gb_error_set(GB_EINVAL, "series '%s' has %zu values for %zu categories",
                                    c->s[i].name ? c->s[i].name : "(unnamed)", c->s[i].n, n);
    char **cats = gbr_calloc(n, sizeof *cats);
    if (cats == NULL)
        return GB_ENOMEM;
    for (size_t i = 0; i < n; i++) {
        cats[i] = gbr_strdup(labels[i] ? labels[i] : "");
        if (cats[i] == NULL) {
            for (size_t j = 0; j < i; j++)
                free(cats[j]);
            free(cats);
            return GB_ENOMEM;
        }
    }
    for (size_t i = 0; i < c->ncat; i++)
        free(c->cats[i]);
    free(c->cats);
    c->cats = cats;
    c->ncat = n;
    return GB_OK;
}

int gb_chart_set_label(gb_chart *c, gb_axis axis, const char *label)
{
    if (check_chart(c) != GB_OK || check_axis(axis) != GB_OK)
        return GB_EINVAL;
    return set_text(&c->ax[axis].label, label);
}

int gb_chart_set_subtitle(gb_chart *c, const char *text)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    return set_text(&c->subtitle, text);
}

int gb_chart_set_range(gb_chart *c, gb_axis axis, double lo, double hi, double step)
{
    if (check_chart(c) != GB_OK || check_axis(axis) != GB_OK)
        return GB_EINVAL;
    if (isinf(lo) || isinf(hi) || (!isnan(lo) && !isnan(hi) && !(lo < hi)))
        return gb_error_set(GB_EINVAL, "bad axis range [%g, %g]", lo, hi);
    if (!isfinite(step) || step < 0)
        return gb_error_set(GB_EINVAL, "bad tick step %g", step);
    if (axis == GB_AXIS_X && (c->kind == GB_CHART_BARS || c->ncat > 0))
        return gb_error_set(GB_EINVAL, "a categorical x axis takes no range");
    c->ax[axis].lo = lo;
    c->ax[axis].hi = hi;
    c->ax[axis].step = step;
    return GB_OK;
}

int gb_chart_set_log(gb_chart *c, gb_axis axis, int on)
{
    if (check_chart(c) != GB_OK || check_axis(axis) != GB_OK)
        return GB_EINVAL;
    if (axis == GB_AXIS_X && on && c->kind != GB_CHART_LINE)
        return gb_error_set(GB_EINVAL, "only line charts take a log x axis");
    c->ax[axis].log = on != 0;
    return GB_OK;
}

int gb_chart_set_format(gb_chart *c, gb_axis axis, gb_tick_format fmt, const char *unit)
{
    if (check_chart(c) != GB_OK || check_axis(axis) != GB_OK)
        return GB_EINVAL;
    if ((int)fmt < GB_TICKS_AUTO || fmt > GB_TICKS_SCI)
        return gb_error_set(GB_EINVAL, "unknown tick format %d", (int)fmt);
    if (unit != NULL && strlen(unit) >= sizeof c->ax[axis].unit)
        return gb_error_set(GB_EINVAL, "unit '%s' is longer than 31 bytes", unit);
    c->ax[axis].fmt = fmt;
    snprintf(c->ax[axis].unit, sizeof c->ax[axis].unit, "%s", unit ? unit : "");
    return GB_OK;
}

int gb_chart_set_exponent(gb_chart *c, gb_axis axis, int exponent)
{
    if (check_chart(c) != GB_OK || check_axis(axis) != GB_OK)
        return GB_EINVAL;
    if (exponent != GB_EXPONENT_AUTO && (exponent < -300 || exponent > 300))
        return gb_error_set(GB_EINVAL, "axis exponent %d is not in [-300, 300]", exponent);
    c->ax[axis].exp = exponent;
    return GB_OK;
}

int gb_chart_set_mirror(gb_chart *c, double factor)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    if (!isfinite(factor) || factor < 0)
        return gb_error_set(GB_EINVAL, "mirror factor %g is not a positive finite number", factor);
    c->mirror = factor;
    return GB_OK;
}

int gb_chart_set_baseline(gb_chart *c, double value)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    if (isnan(value) || value == INFINITY)
        return gb_error_set(GB_EINVAL, "baseline %g is not finite or -infinity", value);
    c->baseline = value;
    return GB_OK;
}

static int add_ref(gb_chart *c, gb_axis axis, double a, double b, int band, const char *label)
{
    if (check_chart(c) != GB_OK || check_axis(axis) != GB_OK)
        return GB_EINVAL;
    if (!isfinite(a) || !isfinite(b) || (band && !(a < b)))
        return gb_error_set(GB_EINVAL, "bad reference %s [%g, %g]", band ? "band" : "line", a, b);
    if ((band ? c->nbands : c->nlines) >= MAX_REFS)
        return gb_error_set(GB_EINVAL, "more than %d reference %s", MAX_REFS, band ? "bands" : "lines");
    refmark *m = &c->ref[c->nref];
    memset(m, 0, sizeof *m);
    if (label != NULL && label[0] != '\0' && (m->label = gbr_strdup(label)) == NULL)
        return GB_ENOMEM;
    m->axis = axis;
    m->a = a;
    m->b = b;
    m->band = band;
    c->nref++;
    if (band)
        c->nbands++;
    else
        c->nlines++;
    return GB_OK;
}

int gb_chart_add_reference(gb_chart *c, gb_axis axis, double value, const char *label)
{
    return add_ref(c, axis, value, value, 0, label);
}

int gb_chart_add_band(gb_chart *c, gb_axis axis, double lo, double hi, const char *label)
{
    return add_ref(c, axis, lo, hi, 1, label);
}

int gb_chart_set_legend(gb_chart *c, int mode)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    if (mode < -1 || mode > 1)
        return gb_error_set(GB_EINVAL, "legend mode %d is not -1, 0 or 1", mode);
    c->legend = mode;
    return GB_OK;
}

/* ---------------------------------------------------------------------------------
 * Rendering. */

/* One axis as drawn: range, scale and ticks. */
typedef struct scale {
    double lo, hi;        /* in data units */
    int log;
    double p0, p1;        /* pixel positions of lo and hi */
    gb_ticks t;
} scale;

static double sc_t(const scale *s, double v)
{
    return s->log ? log10(v) : v;
}

/* Pixel position of a data value; NaN when it cannot be drawn (gap). */
static double sc_map(const scale *s, double v)
{
    if (!isfinite(v) || (s->log && !(v > 0)))
        return NAN;
    double a = sc_t(s, s->lo), b = sc_t(s, s->hi);
    return s->p0 + (sc_t(s, v) - a) / (b - a) * (s->p1 - s->p0);
}

static double series_x(const series *s, size_t i)
{
    return s->x != NULL ? s->x[i] : (double)i;
}

static double text_w(const char *s, double font_px)
{
    return (double)gbr_utf8_len(s) * CHAR_W * font_px;
}

typedef struct range {
    double lo, hi;
    int any;
} range;

static void range_add(range *r, double v)
{
    if (!isfinite(v))
        return;
    if (!r->any) {
        r->lo = r->hi = v;
        r->any = 1;
    } else {
        if (v < r->lo) r->lo = v;
        if (v > r->hi) r->hi = v;
    }
}

static int usable(double v, int log)
{
    return isfinite(v) && (!log || v > 0);
}

/* Ticks for an axis given the data range: fixed bounds kept, automatic ones widened to
 * whole steps (y) or kept at the data (x, padded by `pad` of the span). */
static int make_scale(const axis_opt *ax, range r, int extend, double pad, size_t target,
                      int include_zero, scale *out)
{
    int fixed_lo = !isnan(ax->lo), fixed_hi = !isnan(ax->hi);
    if (ax->log) {
        double lo, hi;
        if (!r.any) { lo = 1; hi = 10; }
        else { lo = r.lo; hi = r.hi; }
        if (fixed_lo) lo = ax->lo;
        if (fixed_hi) hi = ax->hi;
        if (!(lo > 0) || !(hi > 0) || lo > hi)
            return gb_error_set(GB_EINVAL, "log axis range [%g, %g] is not positive", lo, hi);
        int rc = gb_ticks_log(lo, hi, extend && !(fixed_lo && fixed_hi), ax->fmt, ax->unit, &out->t);
        if (rc != GB_OK)
            return rc;
        out->lo = fixed_lo ? ax->lo : out->t.lo;
        out->hi = fixed_hi ? ax->hi : out->t.hi;
        out->log = 1;
        if (ax->exp != GB_EXPONENT_AUTO)
            gbr_label_ticks(&out->t, ax->fmt, ax->unit, ax->exp);
    } else {
        double lo, hi;
        if (!r.any) { lo = 0; hi = 1; }
        else { lo = r.lo; hi = r.hi; }
        if (include_zero && r.any) {
            if (lo > 0) lo = 0;
            if (hi < 0) hi = 0;
        }
        if (pad > 0 && hi > lo) {
            double d = (hi - lo) * pad;
            if (!(include_zero && lo == 0)) lo -= d;
            if (!(include_zero && hi == 0)) hi += d;
        }
        if (fixed_lo) lo = ax->lo;
        if (fixed_hi) hi = ax->hi;
        if (lo > hi) {
            /* a fixed bound beyond all data: keep the fixed one, span one unit */
            if (fixed_lo) hi = lo + fmax(fabs(lo), 1.0);
            else lo = hi - fmax(fabs(hi), 1.0);
        }
        int both = fixed_lo && fixed_hi;
        int rc = gb_ticks_linear(lo, hi, ax->step, target, extend && !both, ax->fmt, ax->unit, &out->t);
        if (rc != GB_OK)
            return rc;
        out->lo = fixed_lo ? ax->lo : out->t.lo;
        out->hi = fixed_hi ? ax->hi : out->t.hi;
        out->log = 0;
        /* a fixed bound cuts the widened ticks back to the range */
        size_t k = 0;
        for (size_t i = 0; i < out->t.n; i++) {
            double v = out->t.value[i];
            double tol = (out->hi - out->lo) * 1e-9;
            if (v >= out->lo - tol && v <= out->hi + tol) {
                out->t.value[k] = v;
                memmove(out->t.label[k], out->t.label[i], sizeof out->t.label[k]);
                k++;
            }
        }
        out->t.n = k;
        gbr_label_ticks(&out->t, ax->fmt, ax->unit, ax->exp);
    }
    if (!(out->hi > out->lo)) {
        double d = out->lo == 0 ? 1 : fabs(out->lo) / 10;
        out->lo -= d;
        out->hi += d;
    }
    return GB_OK;
}

static double max_label_w(const gb_ticks *t, double font_px)
{
    double w = 0;
    for (size_t i = 0; i < t->n; i++)
        w = fmax(w, text_w(t->label[i], font_px));
    return w;
}

static const char *dash_array(gb_dash d, double w, char *buf, size_t cap)
{
    char a[32], b[32];
    switch (d) {
    case GB_DASH_DASHED:
        gb_number_fixed(3.5 * w, 2, 1, 0, a, sizeof a);
        gb_number_fixed(2.5 * w, 2, 1, 0, b, sizeof b);
        snprintf(buf, cap, "%s %s", a, b);
        return buf;
    case GB_DASH_DOTTED:
        /* zero-length dashes with round caps are dots of diameter w */
        gb_number_fixed(2.2 * w, 2, 1, 0, b, sizeof b);
        snprintf(buf, cap, "0 %s", b);
        return buf;
    default:
        return NULL;
    }
}

static void marker_svg(gb_buf *b, gb_marker m, double x, double y, double r, const char *color,
                       const char *tip)
{
    switch (m) {
    case GB_MARKER_SQUARE:
        gb_buf_append(b, "<rect");
        gbr_attr(b, "x", x - r * 0.9);
        gbr_attr(b, "y", y - r * 0.9);
        gbr_attr(b, "width", 1.8 * r);
        gbr_attr(b, "height", 1.8 * r);
        break;
    case GB_MARKER_TRIANGLE:
    case GB_MARKER_DIAMOND:
        gb_buf_append(b, "<path d=\"M");
        if (m == GB_MARKER_TRIANGLE) {
            gbr_coord(b, x); gb_buf_append(b, " "); gbr_coord(b, y - 1.2 * r);
            gb_buf_append(b, "L"); gbr_coord(b, x + 1.1 * r); gb_buf_append(b, " "); gbr_coord(b, y + 0.8 * r);
            gb_buf_append(b, "L"); gbr_coord(b, x - 1.1 * r); gb_buf_append(b, " "); gbr_coord(b, y + 0.8 * r);
        } else {
            gbr_coord(b, x); gb_buf_append(b, " "); gbr_coord(b, y - 1.25 * r);
            gb_buf_append(b, "L"); gbr_coord(b, x + 1.25 * r); gb_buf_append(b, " "); gbr_coord(b, y);
            gb_buf_append(b, "L"); gbr_coord(b, x); gb_buf_append(b, " "); gbr_coord(b, y + 1.25 * r);
            gb_buf_append(b, "L"); gbr_coord(b, x - 1.25 * r); gb_buf_append(b, " "); gbr_coord(b, y);
        }
        gb_buf_append(b, "Z\"");
        break;
    default:
        gb_buf_append(b, "<circle");
        gbr_attr(b, "cx", x);
        gbr_attr(b, "cy", y);
        gbr_attr(b, "r", r);
        break;
    }
    gb_buf_printf(b, " fill=\"%s\"", color);
    if (tip != NULL) {
        gb_buf_append(b, "><title>");
        gb_buf_append_html(b, tip);
        gb_buf_append(b, "</title></");
        gb_buf_append(b, m == GB_MARKER_SQUARE ? "rect" : (m == GB_MARKER_TRIANGLE || m == GB_MARKER_DIAMOND) ? "path" : "circle");
        gb_buf_append(b, ">");
    } else {
        gb_buf_append(b, "/>");
    }
}

static void text_el(gb_buf *b, double x, double y, const char *anchor, const char *attrs,
                    const char *text)
{
    gb_buf_append(b, "<text");
    gbr_attr(b, "x", x);
    gbr_attr(b, "y", y);
    if (anchor != NULL)
        gb_buf_printf(b, " text-anchor=\"%s\"", anchor);
    if (attrs != NULL)
        gb_buf_printf(b, " %s", attrs);
    gb_buf_append(b, ">");
    gb_buf_append_html(b, text);
    gb_buf_append(b, "</text>");
}

/* "name: x = 1200, y = 0.8532" (or the category label in place of x) into the scratch
 * buffer `tip` (plain text: marker_svg escapes it). Names of any length, no truncation. */
static const char *tooltip(gb_buf *tip, const gb_chart *c, const series *s, double x, double y)
{
    char xs[48], ys[48];
    if (tip->status != GB_OK)
        return "";   /* keep the failure for the caller: reset would clear it */
    gb_format_number(y, 4, ys, sizeof ys);
    gb_buf_reset(tip);
    gb_buf_append(tip, s->name ? s->name : "value");
    long ci = (long)llround(x);
    if (c->ncat > 0 && fabs(x - (double)ci) < 1e-9 && ci >= 0 && (size_t)ci < c->ncat) {
        gb_buf_append(tip, ", ");
        gb_buf_append(tip, c->cats[ci]);
        gb_buf_append(tip, ": ");
        gb_buf_append(tip, ys);
    } else {
        gb_format_number(x, 5, xs, sizeof xs);
        gb_buf_printf(tip, ": x = %s, y = %s", xs, ys);
    }
    return tip->status == GB_OK ? tip->data : "";
}

/* Does the x sequence never decrease (so per-pixel reduction keeps the shape)? */
static int x_monotone(const series *s)
{
    double last = -INFINITY;
    for (size_t i = 0; i < s->n; i++) {
        double x = series_x(s, i);
        if (isnan(x))
            continue;
        if (x < last)
            return 0;
        last = x;
    }
    return 1;
}

typedef struct pt {
    double x, y;   /* pixels; x NaN marks a gap */
    size_t i;      /* index into the series */
} pt;

/* Map a series to pixels, reducing it to first/min/max/last per pixel column when it
 * has more than four points per column; gaps become {NaN}. Returns the count. */
static size_t map_points(const series *s, const scale *sx, const scale *sy, double x0, pt *out,
                         int reduce)
{
    size_t k = 0;
    if (!reduce) {
        for (size_t i = 0; i < s->n; i++) {
            double px = sc_map(sx, series_x(s, i)), py = sc_map(sy, s->y[i]);
            if (isnan(px) || isnan(py)) {
                if (k > 0 && !isnan(out[k - 1].x))
                    out[k++] = (pt){ NAN, NAN, i };
                continue;
            }
            out[k++] = (pt){ px, py, i };
        }
        return k;
    }
    long col = -1;
    pt first = { 0 }, lo = { 0 }, hi = { 0 }, last = { 0 };
    int open = 0;
    for (size_t i = 0; i <= s->n; i++) {
        double px = NAN, py = NAN;
        if (i < s->n) {
            px = sc_map(sx, series_x(s, i));
            py = sc_map(sy, s->y[i]);
        }
        int gap = isnan(px) || isnan(py);
        long c = gap ? -2 : (long)floor(px - x0);
        if (open && (gap || c != col)) {
            pt four[4] = { first, lo, hi, last };
            /* emit in series order, without repeats */
            for (int a = 0; a < 4; a++)
                for (int b2 = a + 1; b2 < 4; b2++)
                    if (four[b2].i < four[a].i) { pt t = four[a]; four[a] = four[b2]; four[b2] = t; }
            for (int a = 0; a < 4; a++)
                if (a == 0 || four[a].i != four[a - 1].i)
                    out[k++] = four[a];
            open = 0;
        }
        if (i == s->n)
            break;
        if (gap) {
            if (k > 0 && !isnan(out[k - 1].x))
                out[k++] = (pt){ NAN, NAN, i };
            continue;
        }
        pt p = { px, py, i };
        if (!open) {
            first = lo = hi = last = p;
            col = c;
            open = 1;
        } else {
            /* pixel y grows downwards: lo is the smallest value, the largest pixel y */
            if (p.y > lo.y) lo = p;
            if (p.y < hi.y) hi = p;
            last = p;
        }
    }
    return k;
}

static int any_finite(const gb_chart *c)
{
    for (size_t i = 0; i < c->ns; i++)
        for (size_t j = 0; j < c->s[i].n; j++)
            if (isfinite(c->s[i].y[j]) && isfinite(series_x(&c->s[i], j)))
                return 1;
    return 0;
}

typedef struct layout {
    double W, H;
    double x0, x1, y0, y1;   /* plot area: x0 left, x1 right, y0 top, y1 bottom (pixels) */
    double title_y, subtitle_y, legend_y;
    size_t legend_rows;
    int rotate_cats;
    size_t cat_every;
} layout;

typedef struct legend_item {
    const series *s;
    double w;
} legend_item;

static void legend_swatch(gb_buf *b, const gb_chart *c, const series *s, double x, double y)
{
    if (c->kind == GB_CHART_BARS) {
        gb_buf_append(b, "<rect");
        gbr_attr(b, "x", x + 4);
        gbr_attr(b, "y", y - 5);
        gbr_attr(b, "width", 14);
        gbr_attr(b, "height", 10);
        gb_buf_printf(b, " fill=\"%s\"/>", s->color);
        return;
    }
    if (c->kind == GB_CHART_STEMS) {
        gb_buf_append(b, "<path d=\"M");
        gbr_coord(b, x + 11); gb_buf_append(b, " "); gbr_coord(b, y + 6);
        gb_buf_append(b, "V"); gbr_coord(b, y - 2);
        gb_buf_printf(b, "\" stroke=\"%s\"", s->color);
        gbr_attr(b, "stroke-width", fmin(s->st.line_width, 2.5));
        gb_buf_append(b, "/>");
        marker_svg(b, s->st.marker ? s->st.marker : GB_MARKER_CIRCLE, x + 11, y - 3, 2.8, s->color, NULL);
        return;
    }
    if (s->st.dash != GB_DASH_NONE) {
        char da[64];
        const char *dash = dash_array(s->st.dash, s->st.line_width, da, sizeof da);
        gb_buf_append(b, "<path d=\"M");
        gbr_coord(b, x); gb_buf_append(b, " "); gbr_coord(b, y);
        gb_buf_append(b, "H"); gbr_coord(b, x + 22);
        gb_buf_printf(b, "\" fill=\"none\" stroke=\"%s\"", s->color);
        gbr_attr(b, "stroke-width", s->st.line_width);
        if (dash != NULL)
            gb_buf_printf(b, " stroke-dasharray=\"%s\" stroke-linecap=\"round\"", dash);
        gb_buf_append(b, "/>");
    }
    if (s->st.marker != GB_MARKER_NONE)
        marker_svg(b, s->st.marker, x + 11, y, 3 + s->st.line_width / 4, s->color, NULL);
}

#define RIGHT_AXIS " (right axis)"

static double legend_text_w(const series *s, int two_axes)
{
    return text_w(s->name, 11.5) + (two_axes && s->st.y2 ? text_w(RIGHT_AXIS, 11.5) : 0);
}

/* An axis title: the label, then what the ticks put in the title ("(µm)"); NULL when
 * both are empty. */
static const char *axis_title(const char *label, const gb_ticks *t, char *buf, size_t cap)
{
    int has_l = label != NULL && label[0] != '\0', has_t = t->title[0] != '\0';
    if (!has_l && !has_t)
        return NULL;
    snprintf(buf, cap, "%s%s%s", has_l ? label : "", has_l && has_t ? " " : "", has_t ? t->title : "");
    return buf;
}

/* The plot-area outline, gridlines, ticks and labels of one axis. */
static void draw_y_axis(gb_buf *b, const scale *sy, const layout *L, int right, const char *label0)
{
    char tbuf[400];
    const char *label = axis_title(label0, &sy->t, tbuf, sizeof tbuf);
    double xa = right ? L->x1 : L->x0;
    gb_buf_append(b, "<g class=\"gb-axis\" fill=\"#333333\" font-size=\"11\">");
    for (size_t i = 0; i < sy->t.n; i++) {
        double py = sc_map(sy, sy->t.value[i]);
        if (isnan(py) || py < L->y0 - 0.5 || py > L->y1 + 0.5)
            continue;
        gb_buf_append(b, "<path d=\"M");
        gbr_coord(b, right ? xa : xa - 4); gb_buf_append(b, " "); gbr_coord(b, py);
        gb_buf_append(b, "h4\" stroke=\"#444444\"/>");
        text_el(b, right ? xa + 7 : xa - 7, py + 3.8, right ? "start" : "end", NULL, sy->t.label[i]);
    }
    if (label != NULL) {
        double cx = right ? L->W - 12 : 14, cy = 0.5 * (L->y0 + L->y1);
        char attrs[200], num[3][32];
        gb_number_fixed(right ? 90 : -90, 0, 1, 0, num[0], sizeof num[0]);
        gb_number_fixed(cx, 2, 1, 0, num[1], sizeof num[1]);
        gb_number_fixed(cy, 2, 1, 0, num[2], sizeof num[2]);
        /* a title longer than the plot's height (plus its margins) gets a smaller font */
        double room = L->y1 - L->y0 + 24, fs = 12;
        if (text_w(label, fs) > room)
            fs = fmax(8, floor(room / text_w(label, 1) * 2) / 2);
        char fsz[16];
        gb_number_fixed(fs, 1, 1, 0, fsz, sizeof fsz);
        snprintf(attrs, sizeof attrs, "font-size=\"%s\" fill=\"#222222\" transform=\"rotate(%s %s %s)\"",
                 fsz, num[0], num[1], num[2]);
        text_el(b, cx, cy, "middle", attrs, label);
    }
    gb_buf_append(b, "</g>");
}

static void grid_lines(gb_buf *b, const scale *sx, const scale *sy, const layout *L, int vertical)
{
    gb_buf_append(b, "<g class=\"gb-grid\" stroke=\"#e3e3e3\" stroke-width=\"1\" shape-rendering=\"crispEdges\">");
    for (size_t i = 0; i < sy->t.n; i++) {
        double py = sc_map(sy, sy->t.value[i]);
        if (isnan(py) || py < L->y0 + 0.5 || py > L->y1 - 0.5)
            continue;
        gb_buf_append(b, "<path d=\"M");
        gbr_coord(b, L->x0); gb_buf_append(b, " "); gbr_coord(b, py);
        gb_buf_append(b, "H"); gbr_coord(b, L->x1); gb_buf_append(b, "\"/>");
    }
    if (vertical)
        for (size_t i = 0; i < sx->t.n; i++) {
            double px = sc_map(sx, sx->t.value[i]);
            if (isnan(px) || px < L->x0 + 0.5 || px > L->x1 - 0.5)
                continue;
            gb_buf_append(b, "<path d=\"M");
            gbr_coord(b, px); gb_buf_append(b, " "); gbr_coord(b, L->y0);
            gb_buf_append(b, "V"); gbr_coord(b, L->y1); gb_buf_append(b, "\"/>");
        }
    gb_buf_append(b, "</g>");
}

/* A centred line (title, subtitle) that stays inside the chart: centred on the plot
 * area, moved inwards when it would cross an edge, and set smaller (down to 8 px) when
 * it is wider than the chart. `bold` widens the estimate for a bold face. */
static void fitted_text(gb_buf *b, const layout *L, double y, double font, double bold,
                        const char *attrs, const char *text)
{
    double room = L->W - 8, w = text_w(text, font) * bold;
    if (w > room) {
        font = fmax(8, floor(font * room / w * 2) / 2);
        w = text_w(text, font) * bold;
    }
    double cx = 0.5 * (L->x0 + L->x1);
    cx = fmax(cx, 0.5 * w + 4);
    cx = fmin(cx, L->W - 0.5 * w - 4);
    char a[256], fs[16];
    gb_number_fixed(font, 1, 1, 0, fs, sizeof fs);
    snprintf(a, sizeof a, "font-size=\"%s\" %s", fs, attrs);
    text_el(b, cx, y, "middle", a, text);
}

static const char *kind_name(gb_chart_kind k)
{
    return k == GB_CHART_BARS ? "Bar chart" : k == GB_CHART_STEMS ? "Stem chart" : "Line chart";
}

/* What render() has worked out before it draws: the data ranges, the layout, the
 * scales and the legend's items (one chart, filled in section by section). */
typedef struct frame {
    const char *id;
    int cat;              /* a category x axis */
    int two_axes;         /* a right axis: series on it, or the mirror */
    int mirror;
    int markers;          /* some series has markers */
    int show_legend;
    range rx, ry[2];      /* data ranges: x, left and right y */
    layout L;
    double y;             /* the top layout's running position (pixels) */
    scale sx, sy[2];
    legend_item items[64];
    size_t nitems;
} frame;

/* The x range of the series points usable on both axes and of the x references, and
 * the y ranges of the points inside a fixed x range and of the y references. */
static void data_ranges(const gb_chart *c, frame *F)
{
    const axis_opt *ax = &c->ax[GB_AXIS_X];
    const int cat = F->cat;
    range *rx = &F->rx, *ry = F->ry;
    int markers = 0;
    for (size_t i = 0; i < c->ns; i++) {
        const series *s = &c->s[i];
        markers |= s->st.marker != GB_MARKER_NONE;
        for (size_t j = 0; j < s->n; j++) {
            double x = series_x(s, j);
            if (usable(x, ax->log) && usable(s->y[j], c->ax[s->st.y2 ? GB_AXIS_Y2 : GB_AXIS_Y].log))
                range_add(rx, x);
        }
    }
    for (size_t i = 0; i < c->nref; i++)
        if (c->ref[i].axis == GB_AXIS_X) {
            if (usable(c->ref[i].a, ax->log)) range_add(rx, c->ref[i].a);
            if (usable(c->ref[i].b, ax->log)) range_add(rx, c->ref[i].b);
        }
    double xlo_f = isnan(ax->lo) ? -INFINITY : ax->lo, xhi_f = isnan(ax->hi) ? INFINITY : ax->hi;
    for (size_t i = 0; i < c->ns; i++) {
        const series *s = &c->s[i];
        gb_axis ya = s->st.y2 ? GB_AXIS_Y2 : GB_AXIS_Y;
        for (size_t j = 0; j < s->n; j++) {
            double x = series_x(s, j);
            if (!cat && (!usable(x, ax->log) || x < xlo_f || x > xhi_f))
                continue;
            if (usable(s->y[j], c->ax[ya].log))
                range_add(&ry[ya - 1], s->y[j]);
        }
    }
    for (size_t i = 0; i < c->nref; i++)
        if (c->ref[i].axis != GB_AXIS_X) {
            int k = c->ref[i].axis - 1;
            if (usable(c->ref[i].a, c->ax[c->ref[i].axis].log)) range_add(&ry[k], c->ref[i].a);
            if (usable(c->ref[i].b, c->ax[c->ref[i].axis].log)) range_add(&ry[k], c->ref[i].b);
        }
    F->markers = markers;
}

/* Title, subtitle and legend rows from the top; the y scales (ticks for the plot height
 * left, the mirror's), whose labels set the plot's left and right edges. */
static int layout_y(const gb_chart *c, int width, int height, frame *F)
{
    layout *L = &F->L;
    range *ry = F->ry;
    scale *sy = F->sy;
    const int mirror = F->mirror;
    L->W = width;
    L->H = height;
    double y = 6;
    if (c->title) { L->title_y = y + 15; y += 22; }
    if (c->subtitle) { L->subtitle_y = y + 12; y += 17; }
    F->show_legend = c->legend == 1 || (c->legend == -1 && c->ns > 0);
    if (c->legend == -1) {
        F->show_legend = 0;
        for (size_t i = 0; i < c->ns; i++)
            F->show_legend |= c->s[i].name != NULL;
    }

    int include_zero = c->kind != GB_CHART_LINE && c->baseline == 0;
    if (c->kind != GB_CHART_LINE && isfinite(c->baseline) && c->baseline != 0)
        for (int k = 0; k < 2; k++)
            if (ry[k].any)
                range_add(&ry[k], c->baseline);
    double est_plot_h = height - y - 60;
    size_t ytarget = (size_t)fmin(8, fmax(3, floor(est_plot_h / 48)));
    for (int k = 0; k < 2; k++) {
        if (k == 1 && !F->two_axes)
            break;
        int rc = make_scale(&c->ax[GB_AXIS_Y + k], ry[k], 1, 0, ytarget, include_zero, &sy[k]);
        if (rc != GB_OK)
            return rc;
    }
    if (mirror) {
        /* the same positions in the other unit: ticks of [lo, hi] x factor, not widened */
        const axis_opt *a2 = &c->ax[GB_AXIS_Y2];
        double f = c->mirror;
        int rc = gb_ticks_linear(sy[0].lo * f, sy[0].hi * f, 0, ytarget, 0, a2->fmt, a2->unit, &sy[1].t);
        if (rc != GB_OK)
            return rc;
        gbr_label_ticks(&sy[1].t, a2->fmt, a2->unit, a2->exp);
        sy[1].lo = sy[0].lo * f;
        sy[1].hi = sy[0].hi * f;
        sy[1].log = 0;
        F->two_axes = 1;   /* from here on: draw the right axis */
    }
    double yl_w = max_label_w(&sy[0].t, 11);
    char tb0[400];
    L->x0 = (axis_title(c->ax[GB_AXIS_Y].label, &sy[0].t, tb0, sizeof tb0) ? 24 : 6) + yl_w + 9;
    if (F->two_axes) {
        double w2 = max_label_w(&sy[1].t, 11);
        L->x1 = width - ((axis_title(c->ax[GB_AXIS_Y2].label, &sy[1].t, tb0, sizeof tb0) ? 24 : 6) + w2 + 9);
    } else {
        L->x1 = width - 14;
    }
    if (L->x1 - L->x0 < 40)
        return gb_error_set(GB_EINVAL, "chart width %d leaves no room for the plot", width);
    F->y = y;
    return GB_OK;
}

/* The legend's items and how many rows they take inside the plot width. */
static void layout_legend(const gb_chart *c, frame *F)
{
    layout *L = &F->L;
    legend_item *items = F->items;
    size_t nitems = 0;
    double y = F->y;
    if (F->show_legend) {
        for (size_t i = 0; i < c->ns && nitems < 64; i++) {
            if (c->s[i].name == NULL)
                continue;
            items[nitems].s = &c->s[i];
            items[nitems].w = 28 + legend_text_w(&c->s[i], F->two_axes) + 16;
            nitems++;
        }
        double row_w = 0;
        L->legend_rows = nitems > 0 ? 1 : 0;
        for (size_t i = 0; i < nitems; i++) {
            if (row_w > 0 && row_w + items[i].w > L->x1 - L->x0) {
                L->legend_rows++;
                row_w = 0;
            }
            row_w += items[i].w;
        }
        L->legend_y = y + 10;
        y += 17.0 * (double)L->legend_rows + (L->legend_rows ? 2 : 0);
    }
    L->y0 = y + 8;
    F->nitems = nitems;
    F->y = y;
}

/* The x scale (categories, or ticks thinned until their labels do not collide) and the
 * bottom edge of the plot; the pixel ends of every scale. */
static int layout_x(const gb_chart *c, int height, frame *F)
{
    const axis_opt *ax = &c->ax[GB_AXIS_X];
    const range rx = F->rx;
    layout *L = &F->L;
    scale *sx = &F->sx, *sy = F->sy;
    double bottom = 22;   /* tick labels; the title's row is added with the x ticks */
    L->cat_every = 1;
    if (F->cat) {
        sx->lo = -0.5;
        sx->hi = (double)c->ncat - 0.5;
        sx->t.n = 0;
        double gw = (L->x1 - L->x0) / (double)c->ncat;
        double wmax = 0;
        for (size_t i = 0; i < c->ncat; i++)
            wmax = fmax(wmax, text_w(c->cats[i], 11));
        if (wmax > gw - 6) {
            L->rotate_cats = 1;
            double rot_h = fmin(wmax, 120) * 0.5 + 6;
            bottom += rot_h;
            /* labels at 30 degrees stand gw/2 apart: keep about 12 px */
            L->cat_every = (size_t)ceil(24.0 / fmax(gw, 1e-3));
            if (L->cat_every < 1) L->cat_every = 1;
        }
    } else {
        double pad = 0;
        if (isnan(ax->lo) || isnan(ax->hi))
            pad = (F->markers || c->kind == GB_CHART_STEMS) ? 0.03 : 0;
        size_t xtarget = (size_t)fmin(10, fmax(3, floor((L->x1 - L->x0) / 90)));
        for (;;) {
            int rc = make_scale(ax, rx, 0, pad, xtarget, 0, sx);
            if (rc != GB_OK)
                return rc;
            /* round the ends out to whole ticks when that costs little room (a 0..9.998 s
             * record reads better as 0..10) */
            if (!sx->log && isnan(ax->lo) && isnan(ax->hi) && rx.any) {
                scale wide;
                memset(&wide, 0, sizeof wide);
                if (make_scale(ax, rx, 1, pad, xtarget, 0, &wide) == GB_OK
                    && wide.hi - wide.lo <= 1.06 * (sx->hi - sx->lo))
                    *sx = wide;
            }
            if (sx->log || ax->step > 0 || xtarget <= 2 || sx->t.n < 2)
                break;
            /* fewer ticks until neighbouring labels do not collide */
            sx->p0 = L->x0;
            sx->p1 = L->x1;
            double spacing = fabs(sc_map(sx, sx->t.value[1]) - sc_map(sx, sx->t.value[0]));
            if (max_label_w(&sx->t, 11) + 10 < spacing)
                break;
            xtarget--;
        }
    }
    {
        char tb[400];
        if (axis_title(c->ax[GB_AXIS_X].label, &sx->t, tb, sizeof tb) != NULL)
            bottom += 18;
    }
    L->y1 = height - bottom - 6;
    if (L->y1 - L->y0 < 30)
        return gb_error_set(GB_EINVAL, "chart height %d leaves no room for the plot", height);
    sx->p0 = L->x0;
    sx->p1 = L->x1;
    for (int k = 0; k < 2; k++) {
        sy[k].p0 = L->y1;
        sy[k].p1 = L->y0;
    }
    return GB_OK;
}

/* <svg>, its title and description (for screen readers), the clip path, the background,
 * the chart's title and subtitle. */
static void draw_head(gb_buf *b, const gb_chart *c, int width, int height, const frame *F)
{
    const char *id = F->id;
    const layout *L = &F->L;
    const scale *sy = F->sy;
    gb_buf_printf(b, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"gb-chart\" data-chart=\"%s\" "
                     "role=\"img\" aria-label=\"", id);
    gb_buf_append_html(b, c->title ? c->title : kind_name(c->kind));
    gb_buf_printf(b, "\" viewBox=\"0 0 %d %d\" width=\"%d\" height=\"%d\" font-family=\"%s\" "
                     "font-size=\"11\">", width, height, width, height, FONT);
    gb_buf_append(b, "<title>");
    gb_buf_append_html(b, c->title ? c->title : kind_name(c->kind));
    gb_buf_append(b, "</title><desc>");
    {
        char desc[160], lo[48], hi[48];
        snprintf(desc, sizeof desc, "%s with %zu series.", kind_name(c->kind), c->ns);
        gb_buf_append(b, desc);
        for (int k = 0; k < (F->two_axes ? 2 : 1); k++) {
            gb_format_number(sy[k].lo, 4, lo, sizeof lo);
            gb_format_number(sy[k].hi, 4, hi, sizeof hi);
            gb_buf_append(b, k ? " Right axis" : " Vertical axis");
            if (c->ax[GB_AXIS_Y + k].label) {
                gb_buf_append(b, " (");
                gb_buf_append_html(b, c->ax[GB_AXIS_Y + k].label);
                gb_buf_append(b, ")");
            }
            gb_buf_printf(b, " from %s to %s.", lo, hi);
        }
        for (size_t i = 0; i < c->ns; i++) {
            gb_buf_append(b, " ");
            gb_buf_append_html(b, c->s[i].name ? c->s[i].name : "unnamed series");
            gb_buf_printf(b, ": %zu points.", c->s[i].n);
        }
    }
    gb_buf_append(b, "</desc>");
    gb_buf_printf(b, "<defs><clipPath id=\"gbclip-%s\"><rect", id);
    gbr_attr(b, "x", L->x0);
    gbr_attr(b, "y", L->y0);
    gbr_attr(b, "width", L->x1 - L->x0);
    gbr_attr(b, "height", L->y1 - L->y0);
    gb_buf_append(b, "/></clipPath></defs>");
    gb_buf_printf(b, "<rect class=\"gb-bg\" width=\"%d\" height=\"%d\" fill=\"#ffffff\"/>", width, height);

    if (c->title)
        fitted_text(b, L, L->title_y, 14, 1.08, "class=\"gb-title\" font-weight=\"bold\" fill=\"#111111\"",
                    c->title);
    if (c->subtitle)
        fitted_text(b, L, L->subtitle_y, 11.5, 1.0, "fill=\"#555555\"", c->subtitle);
}

/* Bands under the data (after the grid lines). */
static void draw_bands(gb_buf *b, const gb_chart *c, const frame *F)
{
    const char *id = F->id;
    const layout *L = &F->L;
    const scale *sx = &F->sx, *sy = F->sy;
    for (size_t i = 0; i < c->nref; i++) {
        const refmark *m = &c->ref[i];
        if (!m->band)
            continue;
        const scale *s = m->axis == GB_AXIS_X ? sx : &sy[m->axis == GB_AXIS_Y2 && F->two_axes];
        double a = sc_map(s, m->a), z = sc_map(s, m->b);
        if (isnan(a) || isnan(z))
            continue;
        gb_buf_printf(b, "<rect class=\"gb-band\" clip-path=\"url(#gbclip-%s)\"", id);
        if (m->axis == GB_AXIS_X) {
            gbr_attr(b, "x", fmin(a, z)); gbr_attr(b, "y", L->y0);
            gbr_attr(b, "width", fabs(z - a)); gbr_attr(b, "height", L->y1 - L->y0);
        } else {
            gbr_attr(b, "x", L->x0); gbr_attr(b, "y", fmin(a, z));
            gbr_attr(b, "width", L->x1 - L->x0); gbr_attr(b, "height", fabs(z - a));
        }
        gb_buf_append(b, " fill=\"#0072B2\" fill-opacity=\"0.09\">");
        if (m->label) {
            gb_buf_append(b, "<title>");
            gb_buf_append_html(b, m->label);
            gb_buf_append(b, "</title>");
        }
        gb_buf_append(b, "</rect>");
    }
}

/* The zero line of bars and stems whose range spans zero. */
static void draw_zero_line(gb_buf *b, const gb_chart *c, const frame *F)
{
    const layout *L = &F->L;
    const scale *sy = F->sy;
    if (c->kind != GB_CHART_LINE && c->baseline == 0 && !sy[0].log && sy[0].lo < 0 && sy[0].hi > 0) {
        double pz = sc_map(&sy[0], 0);
        gb_buf_append(b, "<path d=\"M");
        gbr_coord(b, L->x0); gb_buf_append(b, " "); gbr_coord(b, pz);
        gb_buf_append(b, "H"); gbr_coord(b, L->x1);
        gb_buf_append(b, "\" stroke=\"#888888\" stroke-width=\"1\" shape-rendering=\"crispEdges\"/>");
    }
}

/* Bar series number nb of nbars: one rect per category. */
static void draw_bars(gb_buf *b, const gb_chart *c, const frame *F, const series *s, const scale *ys,
                      size_t nb, size_t nbars, gb_buf *tip)
{
    const layout *L = &F->L;
    double gw = (L->x1 - L->x0) / (double)c->ncat;
    double inner = gw * (nbars > 1 ? 0.8 : 0.6);
    double bw = inner / (double)nbars;
    double base_v = ys->log || c->baseline == -INFINITY ? ys->lo : c->baseline;
    double base = sc_map(ys, base_v);
    if (isnan(base) || base > L->y1) base = L->y1;
    if (base < L->y0) base = L->y0;
    for (size_t j = 0; j < s->n; j++) {
        double py = sc_map(ys, s->y[j]);
        if (isnan(py))
            continue;
        py = fmax(L->y0 - 2, fmin(L->y1 + 2, py));
        double px = L->x0 + gw * (double)j + 0.5 * (gw - inner) + bw * (double)nb;
        gb_buf_append(b, "<rect");
        gbr_attr(b, "x", px + 0.5);
        gbr_attr(b, "y", fmin(py, base));
        gbr_attr(b, "width", fmax(bw - 1, 0.5));
        gbr_attr(b, "height", fabs(base - py));
        gb_buf_printf(b, " fill=\"%s\"><title>", s->color);
        gb_buf_append_html(b, tooltip(tip, c, s, (double)j, s->y[j]));
        gb_buf_append(b, "</title></rect>");
    }
}

/* Stem series number stem_k of nstems: a dashed stem (none for GB_DASH_NONE) and a
 * marker per point, side-by-side series shifted a little. */
static void draw_stems(gb_buf *b, const gb_chart *c, const frame *F, const series *s, const scale *ys,
                       size_t stem_k, size_t nstems, gb_buf *tip)
{
    const layout *L = &F->L;
    const scale *sx = &F->sx;
    double base_v = ys->log || c->baseline == -INFINITY ? ys->lo : c->baseline;
    double base = sc_map(ys, base_v);
    if (isnan(base) || base > L->y1) base = L->y1;
    if (base < L->y0) base = L->y0;
    /* side-by-side series at one x: shift each by a little */
    double unit = 1;
    if (F->cat) unit = (L->x1 - L->x0) / (double)c->ncat;
    else if (s->n > 1) {
        unit = fabs(sc_map(sx, series_x(s, 1)) - sc_map(sx, series_x(s, 0)));
        if (!isfinite(unit)) unit = 4;
    }
    double dx = nstems > 1 ? fmin(2.5, unit / (double)(nstems + 1)) *
                             ((double)stem_k - 0.5 * (double)(nstems - 1)) : 0;
    char da[64];
    const char *dash = dash_array(s->st.dash, s->st.line_width, da, sizeof da);
    for (size_t j = 0; j < s->n; j++) {
        double px = sc_map(sx, series_x(s, j)), py = sc_map(ys, s->y[j]);
        if (isnan(px) || isnan(py))
            continue;
        px += dx;
        py = fmax(L->y0 - 4, fmin(L->y1 + 4, py));
        gb_buf_append(b, "<g>");
        gb_buf_append(b, "<title>");
        gb_buf_append_html(b, tooltip(tip, c, s, series_x(s, j), s->y[j]));
        gb_buf_append(b, "</title>");
        if (s->st.dash != GB_DASH_NONE) {
            gb_buf_append(b, "<path d=\"M");
            gbr_coord(b, px); gb_buf_append(b, " "); gbr_coord(b, base);
            gb_buf_append(b, "V"); gbr_coord(b, py);
            gb_buf_printf(b, "\" stroke=\"%s\"", s->color);
            gbr_attr(b, "stroke-width", fmin(s->st.line_width, 2.5));
            if (dash)
                gb_buf_printf(b, " stroke-dasharray=\"%s\" stroke-linecap=\"round\"", dash);
            gb_buf_append(b, "/>");
        }
        marker_svg(b, s->st.marker ? s->st.marker : GB_MARKER_CIRCLE, px, py,
                   2.2 + s->st.line_width / 4, s->color, NULL);
        gb_buf_append(b, "</g>");
    }
}

/* A line series: its path (reduced when it has far more points than pixel columns),
 * dots for lone points, then its markers; (*pts)[*pts_cap] is the caller's scratch.
 * GB_ENOMEM when that cannot grow. */
static int draw_line(gb_buf *b, const gb_chart *c, const frame *F, const series *s, const scale *ys,
                     gb_buf *tip, pt **pts, size_t *pts_cap)
{
    const layout *L = &F->L;
    const scale *sx = &F->sx;
    int reduce = s->n > (size_t)(4 * (L->x1 - L->x0)) && x_monotone(s) && !sx->log;
    size_t need = s->n + s->n / 2 + 8;
    if (need > *pts_cap) {
        pt *p = gbr_realloc(*pts, need * sizeof *p);
        if (p == NULL)
            return GB_ENOMEM;
        *pts = p;
        *pts_cap = need;
    }
    pt *const P = *pts;
    size_t np = map_points(s, sx, ys, L->x0, P, reduce);
    if (s->st.dash != GB_DASH_NONE && np > 0) {
        char da[64];
        const char *dash = dash_array(s->st.dash, s->st.line_width, da, sizeof da);
        gb_buf_append(b, "<path d=\"");
        int pen = 0;
        for (size_t k = 0; k < np; k++) {
            if (isnan(P[k].x)) { pen = 0; continue; }
            gb_buf_append(b, pen ? "L" : "M");
            gbr_coord(b, P[k].x); gb_buf_append(b, " "); gbr_coord(b, P[k].y);
            pen = 1;
        }
        gb_buf_printf(b, "\" fill=\"none\" stroke=\"%s\"", s->color);
        gbr_attr(b, "stroke-width", s->st.line_width);
        gb_buf_append(b, " stroke-linejoin=\"round\"");
        if (dash != NULL)
            gb_buf_printf(b, " stroke-dasharray=\"%s\" stroke-linecap=\"round\"", dash);
        gb_buf_append(b, "><title>");
        gb_buf_append_html(b, s->name ? s->name : "series");
        gb_buf_append(b, "</title></path>");
        /* a point with no neighbour draws no line: give it a dot */
        if (s->st.marker == GB_MARKER_NONE)
            for (size_t k = 0; k < np; k++) {
                if (isnan(P[k].x)) continue;
                int alone = (k == 0 || isnan(P[k - 1].x)) && (k + 1 == np || isnan(P[k + 1].x));
                if (!alone) continue;
                marker_svg(b, GB_MARKER_CIRCLE, P[k].x, P[k].y, fmax(2, s->st.line_width),
                           s->color, tooltip(tip, c, s, series_x(s, P[k].i), s->y[P[k].i]));
            }
    }
    if (s->st.marker != GB_MARKER_NONE) {
        gb_buf_append(b, "</g><g class=\"gb-markers\">");
        for (size_t k = 0; k < np; k++) {
            if (isnan(P[k].x))
                continue;
            if (P[k].x < L->x0 - 0.5 || P[k].x > L->x1 + 0.5 || P[k].y < L->y0 - 0.5 ||
                P[k].y > L->y1 + 0.5)
                continue;
            marker_svg(b, s->st.marker, P[k].x, P[k].y, 3 + s->st.line_width / 4,
                       s->color, tooltip(tip, c, s, series_x(s, P[k].i), s->y[P[k].i]));
        }
    }
    return GB_OK;
}

/* Every series in its clipped group. */
static int draw_series(gb_buf *b, const gb_chart *c, const frame *F)
{
    gb_buf tip = GB_BUF_INIT;   /* scratch for tooltips */
    size_t nb = 0;   /* bar series index */
    size_t nbars = 0, nstems = 0;
    for (size_t i = 0; i < c->ns; i++) {
        nbars += c->kind == GB_CHART_BARS;
        nstems += c->kind == GB_CHART_STEMS;
    }
    size_t stem_k = 0;
    pt *pts = NULL;
    size_t pts_cap = 0;
    for (size_t i = 0; i < c->ns; i++) {
        const series *s = &c->s[i];
        const scale *ys = &F->sy[s->st.y2 && F->two_axes];
        gb_buf_printf(b, "<g class=\"gb-series\" data-series=\"%zu\" clip-path=\"url(#gbclip-%s)\">", i, F->id);
        if (c->kind == GB_CHART_BARS) {
            draw_bars(b, c, F, s, ys, nb++, nbars, &tip);
        } else if (c->kind == GB_CHART_STEMS) {
            draw_stems(b, c, F, s, ys, stem_k++, nstems, &tip);
        } else if (draw_line(b, c, F, s, ys, &tip, &pts, &pts_cap) != GB_OK) {
            free(pts);
            gb_buf_free(&tip);
            return GB_ENOMEM;
        }
        gb_buf_append(b, "</g>");
    }
    free(pts);
    int tip_status = tip.status;
    gb_buf_free(&tip);
    return tip_status;
}

/* Reference lines over the data, with their labels. */
static void draw_references(gb_buf *b, const gb_chart *c, const frame *F)
{
    const layout *L = &F->L;
    const scale *sx = &F->sx, *sy = F->sy;
    for (size_t i = 0; i < c->nref; i++) {
        const refmark *m = &c->ref[i];
        if (m->band)
            continue;
        const scale *s = m->axis == GB_AXIS_X ? sx : &sy[m->axis == GB_AXIS_Y2 && F->two_axes];
        double p = sc_map(s, m->a);
        if (isnan(p))
            continue;
        int vert = m->axis == GB_AXIS_X;
        if (vert ? (p < L->x0 || p > L->x1) : (p < L->y0 || p > L->y1))
            continue;
        gb_buf_append(b, "<g class=\"gb-ref\">");
        gb_buf_append(b, "<path d=\"M");
        if (vert) {
            gbr_coord(b, p); gb_buf_append(b, " "); gbr_coord(b, L->y0);
            gb_buf_append(b, "V"); gbr_coord(b, L->y1);
        } else {
            gbr_coord(b, L->x0); gb_buf_append(b, " "); gbr_coord(b, p);
            gb_buf_append(b, "H"); gbr_coord(b, L->x1);
        }
        gb_buf_append(b, "\" stroke=\"#B2182B\" stroke-width=\"1.25\" stroke-dasharray=\"6 4\">");
        if (m->label) {
            gb_buf_append(b, "<title>");
            gb_buf_append_html(b, m->label);
            gb_buf_append(b, "</title>");
        }
        gb_buf_append(b, "</path>");
        if (m->label) {
            /* a white halo keeps the label readable over the data */
            const char *attrs = "font-size=\"10.5\" fill=\"#B2182B\" stroke=\"#ffffff\" "
                                "stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\"";
            if (vert)
                text_el(b, p + 4, L->y0 + 12, "start", attrs, m->label);
            else
                text_el(b, L->x1 - 4, p - 4, "end", attrs, m->label);
        }
        gb_buf_append(b, "</g>");
    }
}

/* "no data" when nothing is finite; the frame and the y axes. */
static void draw_frame(gb_buf *b, const gb_chart *c, const frame *F)
{
    const layout *L = &F->L;
    const scale *sy = F->sy;
    if (!any_finite(c))
        text_el(b, 0.5 * (L->x0 + L->x1), 0.5 * (L->y0 + L->y1) + 4, "middle",
                "font-size=\"13\" fill=\"#888888\"", "no data");

    /* frame and axes */
    gb_buf_append(b, "<g class=\"gb-frame\" fill=\"none\" stroke=\"#444444\" stroke-width=\"1\" shape-rendering=\"crispEdges\">");
    gb_buf_append(b, "<path d=\"M");
    gbr_coord(b, L->x0); gb_buf_append(b, " "); gbr_coord(b, L->y0);
    gb_buf_append(b, "V"); gbr_coord(b, L->y1);
    gb_buf_append(b, "H"); gbr_coord(b, L->x1);
    if (F->two_axes) {
        gb_buf_append(b, "V"); gbr_coord(b, L->y0);
    }
    gb_buf_append(b, "\"/></g>");

    draw_y_axis(b, &sy[0], L, 0, c->ax[GB_AXIS_Y].label);
    if (F->two_axes)
        draw_y_axis(b, &sy[1], L, 1, c->ax[GB_AXIS_Y2].label);
}

/* The x axis: category labels (slanted and cut when they do not fit) or tick labels,
 * and the axis title. */
static void draw_x_axis(gb_buf *b, const gb_chart *c, int height, const frame *F)
{
    const layout *L = &F->L;
    const scale *sx = &F->sx;
    gb_buf_append(b, "<g class=\"gb-axis\" fill=\"#333333\" font-size=\"11\">");
    if (F->cat) {
        double gw = (L->x1 - L->x0) / (double)c->ncat;
        for (size_t i = 0; i < c->ncat; i++) {
            double px = L->x0 + gw * ((double)i + 0.5);
            gb_buf_append(b, "<path d=\"M");
            gbr_coord(b, px); gb_buf_append(b, " "); gbr_coord(b, L->y1);
            gb_buf_append(b, "v4\" stroke=\"#444444\"/>");
            if (i % L->cat_every != 0)
                continue;
            if (L->rotate_cats) {
                char attrs[120], n1[32], n2[32];
                gb_number_fixed(px, 2, 1, 0, n1, sizeof n1);
                gb_number_fixed(L->y1 + 14, 2, 1, 0, n2, sizeof n2);
                snprintf(attrs, sizeof attrs, "transform=\"rotate(-30 %s %s)\"", n1, n2);
                /* at most about 120 px of slanted text; the tooltips keep the full name */
                const char *label = c->cats[i];
                char cut[96];
                if (text_w(label, 11) > 120) {
                    size_t keep = (size_t)(120 / (CHAR_W * 11)) - 1, k = 0, cp = 0;
                    while (label[k] && k < sizeof cut - 4) {
                        if (((unsigned char)label[k] & 0xC0) != 0x80 && cp++ == keep)
                            break;
                        k++;
                    }
                    while (k > 0 && ((unsigned char)label[k] & 0xC0) == 0x80)
                        k--;   /* never cut a UTF-8 sequence */
                    memcpy(cut, label, k);
                    memcpy(cut + k, "\xE2\x80\xA6", 4);   /* ellipsis and NUL */
                    label = cut;
                }
                text_el(b, px, L->y1 + 14, "end", attrs, label);
            } else {
                text_el(b, px, L->y1 + 16, "middle", NULL, c->cats[i]);
            }
        }
    } else {
        for (size_t i = 0; i < sx->t.n; i++) {
            double px = sc_map(sx, sx->t.value[i]);
            if (isnan(px) || px < L->x0 - 0.5 || px > L->x1 + 0.5)
                continue;
            gb_buf_append(b, "<path d=\"M");
            gbr_coord(b, px); gb_buf_append(b, " "); gbr_coord(b, L->y1);
            gb_buf_append(b, "v4\" stroke=\"#444444\"/>");
            text_el(b, px, L->y1 + 16, "middle", NULL, sx->t.label[i]);
        }
    }
    {
        char tbuf[400];
        const char *xt = axis_title(c->ax[GB_AXIS_X].label, &sx->t, tbuf, sizeof tbuf);
        if (xt != NULL) {
            /* a title wider than the chart gets a smaller font */
            double fs = 12, room = L->W - 8;
            if (text_w(xt, fs) > room)
                fs = fmax(8, floor(room / text_w(xt, 1) * 2) / 2);
            char attrs[80], fsz[16];
            gb_number_fixed(fs, 1, 1, 0, fsz, sizeof fsz);
            snprintf(attrs, sizeof attrs, "font-size=\"%s\" fill=\"#222222\"", fsz);
            text_el(b, fmin(fmax(0.5 * (L->x0 + L->x1), 0.5 * text_w(xt, fs) + 4), L->W - 0.5 * text_w(xt, fs) - 4),
                    height - 8, "middle", attrs, xt);
        }
    }
    gb_buf_append(b, "</g>");
}

/* The legend rows above the plot. */
static void draw_legend(gb_buf *b, const gb_chart *c, const frame *F)
{
    const layout *L = &F->L;
    if (F->nitems > 0) {
        gb_buf_append(b, "<g class=\"gb-legend\" font-size=\"11.5\" fill=\"#222222\">");
        double lx = L->x0, ly = L->legend_y;
        for (size_t i = 0; i < F->nitems; i++) {
            if (lx > L->x0 && lx + F->items[i].w > L->x1) {
                lx = L->x0;
                ly += 17;
            }
            legend_swatch(b, c, F->items[i].s, lx, ly);
            gb_buf_append(b, "<text");
            gbr_attr(b, "x", lx + 28);
            gbr_attr(b, "y", ly + 4);
            gb_buf_append(b, ">");
            gb_buf_append_html(b, F->items[i].s->name);
            if (F->two_axes && F->items[i].s->st.y2)
                gb_buf_append(b, RIGHT_AXIS);
            gb_buf_append(b, "</text>");
            lx += F->items[i].w;
        }
        gb_buf_append(b, "</g>");
    }
}

/* render() section by section into f (zeroed by the caller). */
static int render_frame(const gb_chart *c, int width, int height, gb_buf *b, frame *F)
{
    const char *id = c->id[0] ? c->id : "chart";
    F->id = id;
    F->cat = c->ncat > 0;
    int two_axes = 0;
    for (size_t i = 0; i < c->ns; i++)
        two_axes |= c->s[i].st.y2 != 0;
    int mirror = c->mirror > 0;
    F->mirror = mirror;
    F->two_axes = two_axes;
    if (mirror && two_axes)
        return gb_error_set(GB_EINVAL, "chart '%s': a mirrored right axis takes no series of its own",
                            c->title ? c->title : id);
    if (mirror && c->ax[GB_AXIS_Y].log)
        return gb_error_set(GB_EINVAL, "chart '%s': a log axis cannot be mirrored", c->title ? c->title : id);

    data_ranges(c, F);
    int rc = layout_y(c, width, height, F);
    if (rc != GB_OK)
        return rc;
    layout_legend(c, F);
    if ((rc = layout_x(c, height, F)) != GB_OK)
        return rc;

    draw_head(b, c, width, height, F);
    grid_lines(b, &F->sx, &F->sy[0], &F->L, !F->cat);
    draw_bands(b, c, F);
    draw_zero_line(b, c, F);
    if ((rc = draw_series(b, c, F)) != GB_OK)
        return rc;
    draw_references(b, c, F);
    draw_frame(b, c, F);
    draw_x_axis(b, c, height, F);
    draw_legend(b, c, F);
    gb_buf_append(b, "</svg>");
    return b->status;
}

static int render(const gb_chart *c, int width, int height, gb_buf *b)
{
    frame F;
    memset(&F, 0, sizeof F);
    return render_frame(c, width, height, b, &F);
}

int gb_chart_render_svg(const gb_chart *c, int width, int height, gb_buf *out)
{
    if (check_chart(c) != GB_OK)
        return GB_EINVAL;
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "no output buffer");
    if (out->status != GB_OK)
        return out->status;
    if (width < 160 || width > 4000 || height < 120 || height > 4000)
        return gb_error_set(GB_EINVAL, "chart size %d x %d is not within 160..4000 x 120..4000",
                            width, height);
    if (c->kind == GB_CHART_BARS) {
        if (c->ncat == 0)
            return gb_error_set(GB_EINVAL, "bar chart '%s' has no categories", c->title ? c->title : gb_chart_id(c) ? gb_chart_id(c) : "(untitled)");
        for (size_t i = 0; i < c->ns; i++)
            if (c->s[i].n != c->ncat)
                return gb_error_set(GB_EINVAL, "series '%s' has %zu values for %zu categories",
                                    c->s[i].name ? c->s[i].name : "(unnamed)", c->s[i].n, c->ncat);
    }
    size_t mark = out->len;
    int rc = render(c, width, height, out);
    if (rc != GB_OK) {
        /* leave the buffer as it was */
        out->status = GB_OK;
        out->len = mark;
        if (out->data != NULL)
            out->data[mark] = '\0';
        if (gb_error_code() != rc)
            gb_error_set(rc, "cannot render chart: %s", gb_strerror(rc));
    }
    return rc;
}

int gb_chart_write_svg(const gb_chart *c, int width, int height, const char *path)
{
    gb_buf b = GB_BUF_INIT;
    int rc = gb_chart_render_svg(c, width, height, &b);
    if (rc == GB_OK)
        rc = gb_buf_append(&b, "\n");
    if (rc != GB_OK) {
        gb_buf_free(&b);
        return rc;
    }
    gb_atomic_file *f = gb_atomic_open(path);
    if (f == NULL) {
        gb_buf_free(&b);
        return gb_error_code();
    }
    fwrite(b.data, 1, b.len, gb_atomic_stream(f));
    gb_buf_free(&b);
    return gb_atomic_commit(f);
}
