/* gearbench/report.h — SVG charts and the self-contained HTML report (docs/validate.md):
 * line / grouped-bar / stem charts drawn as inline SVG (the paper's Figs. 15-23: TSA
 * overlays, Index_TSA bars, normalised comparisons, order spectra, IAS), and a report
 * page of sections, text, facts, charts, chart grids and tables written in one file
 * with no network references, readable without JavaScript and printable on A4.
 *
 * Objects: gb_buf (a growable string), gb_chart (one plot), gb_report (one page).
 * Every function returns GB_OK or a negative gb_status and records a message; the
 * constructors return NULL. Output is deterministic: the same calls give the same bytes
 * (numbers are formatted by this code, independently of the C locale). Distinct objects
 * may be used from distinct threads; one object must not be shared without a lock. */
#ifndef GEARBENCH_REPORT_H
#define GEARBENCH_REPORT_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/error.h"   /* the gb_status codes every call returns */

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------
 * gb_buf: a growable NUL-terminated string. Zero-initialise it (GB_BUF_INIT or
 * gb_buf_init), append, read `data`/`len`, then gb_buf_free. The first failure is
 * sticky: later appends do nothing and return the same code, so a long sequence of
 * appends can be checked once through `status`. Fields are read-only for callers,
 * except `limit`, which may be set before appending. */
typedef struct gb_buf {
    char *data;    /* the text, NUL-terminated; NULL until the first append */
    size_t len;    /* bytes in data, without the NUL */
    size_t cap;    /* bytes allocated */
    size_t limit;  /* 0 = no limit; otherwise growing past `limit` bytes fails with GB_ENOMEM */
    int status;    /* GB_OK, or the first error (sticky until gb_buf_reset) */
} gb_buf;

#define GB_BUF_INIT { NULL, 0, 0, 0, 0 }

GB_API void gb_buf_init(gb_buf *b);
/* Release the memory and re-initialise (limit is kept). NULL is a no-op. */
GB_API void gb_buf_free(gb_buf *b);
/* Empty the text and clear `status`, keeping the memory. */
GB_API void gb_buf_reset(gb_buf *b);
/* Append s (NULL appends nothing), n bytes of s, or printf-formatted text. GB_ENOMEM
 * on allocation failure or size overflow. Note: %f/%g follow the C locale; the chart
 * and report code never uses them for numbers it writes. */
GB_API int gb_buf_append(gb_buf *b, const char *s);
GB_API int gb_buf_append_n(gb_buf *b, const char *s, size_t n);
GB_API int gb_buf_printf(gb_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Append s escaped for HTML/XML text and attribute values: & < > " ' become entities;
 * control characters other than tab, newline and carriage return become U+FFFD. */
GB_API int gb_buf_append_html(gb_buf *b, const char *s);

/* ---------------------------------------------------------------------------------
 * Axis ticks: "nice" steps of 1, 2 or 5 times a power of ten, labelled in a fixed
 * format. Exposed so that callers (and tests) see what a chart will draw. */
#define GB_TICKS_MAX 32

typedef enum gb_tick_format {
    GB_TICKS_AUTO = 0,  /* short plain numbers, the scale in the axis title: ticks whose
                           largest |value| is in [1e-2, 1e5) print as they are ("0.25",
                           "1200"); other magnitudes are divided by an engineering power
                           of ten 10^e (e a multiple of 3), which the axis title states
                           with the unit: "(µm)" for a prefixable unit (m, s, N, rad, V,
                           A, Hz, Pa, W, J, N m), "(10⁻³ m/s²)" for others, "(×10⁻⁹)"
                           without a unit; a span tiny beside the values (1000.001 ..
                           1000.003) is labelled relative to a round offset, which the
                           title states too ("− 1000 (×10⁻³)"). Never an SI prefix on a
                           bare number, so 1e-3 cannot read as "1 m" (metre). Log axes
                           take one such scale when the scaled ticks all lie in [1e-3,
                           1e5), else each decade is written "10⁻⁹", "2×10⁻⁹". */
    GB_TICKS_PLAIN,     /* "0.25", "1200", "−3" (U+2212 minus) */
    GB_TICKS_SI,        /* engineering notation with an SI prefix: "2.5 n", "1 k", "300 µ";
                           the unit, when given, follows the prefix: "2.5 nm" (give a unit:
                           a bare "1 m" reads as a metre) */
    GB_TICKS_SCI        /* "2.5e−9" */
} gb_tick_format;

/* gb_chart_set_exponent: let the axis choose its power of ten */
#define GB_EXPONENT_AUTO (-1000)

typedef struct gb_ticks {
    double lo, hi;      /* the axis range (widened to whole steps when asked) */
    double step;        /* tick spacing (linear axes); 0 for log axes */
    size_t n;           /* number of ticks, 1 <= n <= GB_TICKS_MAX */
    double value[GB_TICKS_MAX];      /* ascending, within [lo, hi] */
    char label[GB_TICKS_MAX][40];    /* UTF-8, NUL-terminated */
    /* GB_TICKS_AUTO only (0, 0 and "" for the other formats): label i shows
     * (value[i] - offset) / 10^exponent, and `title` is what the axis title adds after
     * its label: "(µm)", "(10⁻³ m/s²)", "(×10⁻⁹)", "− 1200 rpm (10⁻³ rpm)", "(rpm)",
     * or "" for a plain axis without a unit. Units are written with superscripts
     * ("m/s^2" -> "m/s²"). */
    int exponent;
    double offset;
    char title[96];
} gb_ticks;

/* Linear ticks over [lo, hi] (finite, lo <= hi). step > 0 forces the spacing (ticks at
 * the multiples of step inside [lo, hi]; GB_EINVAL if more than GB_TICKS_MAX);
 * step == 0 picks a nice step giving about `target` ticks (2 <= target <= 20; 0 means
 * 6). extend != 0 widens [lo, hi] outwards to whole steps (what a chart does for an
 * automatic range). lo == hi is first widened to lo -+ |lo| / 10 (-+ 1 when lo is 0).
 * Labels use `fmt`, with `unit` (may be NULL) after SI prefixes (GB_TICKS_SI) or in
 * `title` (GB_TICKS_AUTO), all with the decimals the step needs (0.2 -> "0.0", "0.2",
 * ... "1.0"; a step no decimal writes exactly, such as 1/3, gets four significant
 * digits: "0.3333", "0.6667", "1"). Ticks closer to 0 than step/1e9 are exactly 0. GB_EINVAL for non-finite or reversed bounds, a bad step or target. */
GB_API int gb_ticks_linear(double lo, double hi, double step, size_t target, int extend,
                    gb_tick_format fmt, const char *unit, gb_ticks *out);
/* Log ticks over [lo, hi] (0 < lo <= hi, finite): the powers of ten inside, with 2 and
 * 5 times them when the range spans at most two decades, thinned to at most 12 labels.
 * extend != 0 widens to whole decades. GB_EINVAL for lo <= 0 or bad bounds. */
GB_API int gb_ticks_log(double lo, double hi, int extend, gb_tick_format fmt, const char *unit,
                 gb_ticks *out);

/* A number with `sig` (1..15) significant digits, locale-independent: plain in
 * [1e-3, 1e6), else "1.235e−9"; NaN -> "NaN", infinities "∞"/"−∞". Writes at most cap
 * bytes (truncating, always NUL-terminated when cap > 0); returns out. */
GB_API char *gb_format_number(double v, int sig, char *out, size_t cap);

/* A unit for display: "^2" -> "²", "^-1" -> "⁻¹" (UTF-8 superscripts), "m/s^2" ->
 * "m/s²"; NULL -> "". Writes at most cap bytes (NUL-terminated when cap > 0); returns out. */
GB_API char *gb_format_unit(const char *unit, char *out, size_t cap);

/* ---------------------------------------------------------------------------------
 * Charts. */
typedef enum gb_chart_kind {
    GB_CHART_LINE = 0,   /* polylines (with optional markers) over a numeric or categorical x */
    GB_CHART_BARS,       /* grouped bars: one group per category, one bar per series */
    GB_CHART_STEMS       /* stems from 0 (or the log floor) with a head: order spectra */
} gb_chart_kind;

typedef enum gb_axis { GB_AXIS_X = 0, GB_AXIS_Y, GB_AXIS_Y2 } gb_axis;

typedef enum gb_dash { GB_DASH_SOLID = 0, GB_DASH_DASHED, GB_DASH_DOTTED, GB_DASH_NONE } gb_dash;

typedef enum gb_marker {
    GB_MARKER_NONE = 0, GB_MARKER_CIRCLE, GB_MARKER_SQUARE, GB_MARKER_TRIANGLE, GB_MARKER_DIAMOND
} gb_marker;

/* How a series is drawn. All-zero (or a NULL pointer) means: the next colour of the
 * palette, solid line, no marker, default width, left y axis. */
typedef struct gb_series_style {
    const char *color;   /* "#rrggbb" (checked: GB_EINVAL otherwise), NULL = palette */
    gb_dash dash;        /* lines and stems; GB_DASH_NONE draws markers only */
    gb_marker marker;    /* lines: a marker at every (kept) point; stems: the head shape */
    double line_width;   /* px in the SVG's coordinates, 0 = 1.75 (0 < w <= 10) */
    int y2;              /* non-zero: plot against the secondary (right) y axis */
} gb_series_style;

/* The colour-blind-safe palette (Okabe & Ito): blue #0072B2, vermillion #D55E00, bluish
 * green #009E73, reddish purple #CC79A7, orange #E69F00, sky blue #56B4E9, black; index
 * i wraps around. Solid line, no marker. */
GB_API gb_series_style gb_style_palette(size_t i);
/* The paper's Fig. 23 convention: experiment solid black, model grey (#808080) dotted. */
GB_API gb_series_style gb_style_experiment(void);
GB_API gb_series_style gb_style_model(void);

typedef struct gb_chart gb_chart;

/* A chart with a title and axis labels (each may be NULL or ""; copied). NULL with
 * GB_EINVAL for an unknown kind, GB_ENOMEM when out of memory. */
GB_API gb_chart *gb_chart_create(gb_chart_kind kind, const char *title, const char *x_label,
                          const char *y_label);
GB_API void gb_chart_destroy(gb_chart *c);   /* NULL is a no-op */

/* The chart's id, used as `data-chart="<id>"` and as its anchor in a report:
 * 1..64 characters of [A-Za-z0-9_-] (GB_EINVAL otherwise). Default: none (a report
 * assigns "chart-N"; a standalone render uses "chart"). */
GB_API int gb_chart_set_id(gb_chart *c, const char *id);
GB_API const char *gb_chart_id(const gb_chart *c);   /* NULL when unset */

/* Add a series of n points (copied; n == 0 is allowed and draws nothing but its legend
 * entry). x may be NULL: x[i] = i, which with categories means category i. NaN or
 * infinite y (and x) are gaps: lines break there, bars and stems are left out. For
 * BARS, x must be NULL and n equal to the number of categories (checked here when the
 * categories are set, else when rendering). name may be NULL (no legend entry).
 * GB_EINVAL for a NULL y with n > 0, a bad style or x given to BARS; GB_ENOMEM. */
GB_API int gb_chart_add_series(gb_chart *c, const char *name, const double *x, const double *y,
                        size_t n, const gb_series_style *style);
GB_API size_t gb_chart_series_count(const gb_chart *c);

/* Categorical x axis: labels[0..n-1] (copied; 1 <= n <= 1000) sit at x = 0..n-1.
 * Required for BARS; allowed for LINE and STEMS. Replaces earlier categories. */
GB_API int gb_chart_set_categories(gb_chart *c, const char *const *labels, size_t n);

/* Axis label (GB_AXIS_Y2 names the right axis; it is drawn when a series uses it). */
GB_API int gb_chart_set_label(gb_chart *c, gb_axis axis, const char *label);
/* Fixed range on an axis: NaN for either bound keeps it automatic; step > 0 fixes the
 * tick spacing (0 = nice automatic), e.g. (0, 360, 45) for an angle over a revolution.
 * Data outside a fixed range is clipped. GB_EINVAL for lo >= hi, a negative or
 * non-finite step, or a range on the x axis of a categorical chart. */
GB_API int gb_chart_set_range(gb_chart *c, gb_axis axis, double lo, double hi, double step);
/* Log scale on GB_AXIS_Y, GB_AXIS_Y2 or (LINE only) GB_AXIS_X; values <= 0 become
 * gaps on that axis. Bars and stems on a log axis start at the axis floor. */
GB_API int gb_chart_set_log(gb_chart *c, gb_axis axis, int on);
/* Tick label format and unit (may be NULL; copied, up to 31 bytes) for an axis. With
 * GB_TICKS_AUTO (the default) the unit and the scale go into the axis title:
 * "TE (µm)", "acceleration (10⁻³ m/s²)"; with GB_TICKS_SI into every label. */
GB_API int gb_chart_set_format(gb_chart *c, gb_axis axis, gb_tick_format fmt, const char *unit);
/* GB_TICKS_AUTO axes: divide the values by 10^exponent (-300..300, shown in the title
 * as a prefix or power of ten) instead of choosing the scale from the data, so that the
 * small multiples of a grid share one unit (GB_EXPONENT_AUTO: choose; the default). */
GB_API int gb_chart_set_exponent(gb_chart *c, gb_axis axis, int exponent);
/* The right axis as a second scale of the left one: right = factor x left (factor > 0
 * and finite; 0 removes it), e.g. a TE in m on the left and the same TE as a worm
 * angle in rad on the right. Its label and unit come from gb_chart_set_label and
 * gb_chart_set_format on GB_AXIS_Y2. GB_EINVAL for a bad factor; rendering gives
 * GB_EINVAL when a series also plots against GB_AXIS_Y2 or the left axis is log. */
GB_API int gb_chart_set_mirror(gb_chart *c, double factor);
/* Where bars and stems start on their y axes (default 0; -INFINITY: the bottom of the
 * axis, as for amplitudes in dB). A log axis always starts them at its floor. */
GB_API int gb_chart_set_baseline(gb_chart *c, double value);
/* A reference line across the plot at `value` on `axis` (e.g. a tolerance), dashed,
 * with an optional label (copied). Up to 16 per chart; the automatic range includes it. */
GB_API int gb_chart_add_reference(gb_chart *c, gb_axis axis, double value, const char *label);
/* A shaded band lo..hi on `axis` (e.g. a tolerance band), optional label. Up to 16. */
GB_API int gb_chart_add_band(gb_chart *c, gb_axis axis, double lo, double hi, const char *label);
/* Legend: -1 automatic (shown when at least one series has a name), 0 hidden, 1 shown. */
GB_API int gb_chart_set_legend(gb_chart *c, int mode);
/* A short text under the title (copied), e.g. "1200 rpm, 8 N m"; NULL clears. */
GB_API int gb_chart_set_subtitle(gb_chart *c, const char *text);

/* Append the chart as one inline <svg> element to out: viewBox 0 0 width height,
 * class="gb-chart", data-chart="<id>", role="img", aria-label = title, a <title> and
 * <desc>, axes with nice ticks, gridlines, legend, and a <title> tooltip on every
 * marker, bar and stem (and on each line: the series name). Series longer than about
 * four points per horizontal pixel are reduced to their per-pixel minimum and maximum,
 * so the envelope of an IAS record survives and the file stays small. Empty charts,
 * single points and constant data draw sensible axes. 160 <= width <= 4000,
 * 120 <= height <= 4000 (GB_EINVAL otherwise); GB_EINVAL for a BARS chart without
 * categories or with a series of the wrong length; GB_ENOMEM. On error out keeps
 * what it had before the call. The chart is not modified (const: renders may run
 * concurrently on one chart). */
GB_API int gb_chart_render_svg(const gb_chart *c, int width, int height, gb_buf *out);
/* The same SVG as a standalone file, written through gb_atomic_open/commit
 * (GB_ECANTCREAT, GB_EIO). */
GB_API int gb_chart_write_svg(const gb_chart *c, int width, int height, const char *path);

/* ---------------------------------------------------------------------------------
 * Reports: one HTML page built in order, then written. Calls append to the page in
 * the order they are made; a table or a grid is open between its begin and end and
 * only rows (table) or charts (grid) may be added meanwhile (GB_EINVAL otherwise).
 * Ids (sections, charts, tables) are 1..64 characters of [A-Za-z0-9_-], unique within
 * the page (GB_EINVAL for a bad or repeated id). Text arguments are plain text (escaped
 * here), never HTML. */
typedef struct gb_report gb_report;

/* A page titled `title` (non-empty; copied). NULL with GB_EINVAL or GB_ENOMEM. */
GB_API gb_report *gb_report_create(const char *title);
GB_API void gb_report_destroy(gb_report *r);   /* NULL is a no-op */

/* A line under the title (e.g. the campaign name and file), NULL clears. */
GB_API int gb_report_set_subtitle(gb_report *r, const char *text);
/* The footer: "Generated by <tool_version> on <date>". Both strings come from the
 * caller (the library never reads the clock, so output is reproducible); either may be
 * NULL to leave it out. */
GB_API int gb_report_set_footer(gb_report *r, const char *tool_version, const char *date);

/* A section heading (h2, id required) or a subsection (h3, id may be NULL for no
 * anchor). Headings with an id are listed in the table of contents, which is drawn
 * after the title when the page has at least two of them. */
GB_API int gb_report_section(gb_report *r, const char *id, const char *heading);
GB_API int gb_report_subsection(gb_report *r, const char *id, const char *heading);
/* A paragraph of plain text. */
GB_API int gb_report_paragraph(gb_report *r, const char *text);
/* A highlighted note: level "info", "pass", "warn" or "fail" (GB_EINVAL otherwise),
 * e.g. an overall verdict or "worm tape left uncorrected". */
GB_API int gb_report_note(gb_report *r, const char *level, const char *text);
/* One key-value line; consecutive facts form one facts list. */
GB_API int gb_report_fact(gb_report *r, const char *key, const char *value);

/* Add a chart as a figure with an optional caption ("Fig. N. caption" numbering is
 * automatic). The report takes ownership of `chart` in every case (it is destroyed
 * even when the call fails), renders it now and frees it. Without an id the chart gets
 * "chart-N". Default size 960 x 400 (the _sized variant takes width x height, see
 * gb_chart_render_svg); inside a grid the size is the grid's cell size. */
GB_API int gb_report_add_chart(gb_report *r, gb_chart *chart, const char *caption);
GB_API int gb_report_add_chart_sized(gb_report *r, gb_chart *chart, const char *caption,
                              int width, int height);

/* A grid of small multiples (e.g. 3 x 3 TSA overlays, one per test): charts added
 * until gb_report_grid_end fill it row by row, `columns` (1..6) per row, each cell
 * rendered at cell_width x cell_height (0, 0 = 960/columns wide, 3/4 as high). The
 * caption (optional) describes the whole grid; each chart's own caption labels its
 * cell. id may be NULL. */
GB_API int gb_report_grid_begin(gb_report *r, const char *id, size_t columns, int cell_width,
                         int cell_height, const char *caption);
GB_API int gb_report_grid_end(gb_report *r);

/* A table with n_columns (1..64) headers; id may be NULL ("table-N"), caption may be
 * NULL. Then rows, then end. */
GB_API int gb_report_table_begin(gb_report *r, const char *id, const char *caption,
                          const char *const *headers, size_t n_columns);
/* One row of n_columns cells (a NULL cell is empty). classes may be NULL, or hold one
 * entry per cell (NULL = none): a space-separated list of "pass", "fail", "warn" (a
 * coloured badge with a check/cross/warning sign, readable in black and white), "num"
 * (right-aligned, tabular figures) and "muted"; other words give GB_EINVAL. */
GB_API int gb_report_table_row(gb_report *r, const char *const *cells, const char *const *classes);
GB_API int gb_report_table_end(gb_report *r);

/* The whole page (<!DOCTYPE html> ... </html>) appended to out. GB_EINVAL while a
 * table or grid is open; GB_ENOMEM. */
GB_API int gb_report_render(const gb_report *r, gb_buf *out);
/* Render and write to path through gb_atomic_open/commit: GB_ECANTCREAT when the file
 * cannot be created (nothing is left behind), GB_EIO when writing fails. */
GB_API int gb_report_write(const gb_report *r, const char *path);

/* Testing hook (curl's torture idea): make the k-th allocation (k >= 0, counting from
 * this call) made by the buf/chart/report code on this thread fail; k < 0 disables.
 * Returns the number of allocations counted since the previous call, so a test can
 * learn how many a scenario makes and then fail each in turn. */
GB_API long gb_report_debug_fail_alloc(long k);

#ifdef __cplusplus
}
#endif
#endif
