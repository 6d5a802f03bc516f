/* Internals shared by the buffer, axis, chart and report code (include/gearbench/report.h):
 * the counted allocator behind gb_report_debug_fail_alloc, and locale-independent
 * number formatting so that the SVG/HTML bytes never depend on the C locale. */
#ifndef GB_REPORT_INTERNAL_H
#define GB_REPORT_INTERNAL_H

#include <stddef.h>

#include "gearbench/report.h"
#include "common/number_format.h"

/* malloc/calloc/realloc/strdup that count, and fail on request (debug hook). Each
 * records GB_ENOMEM "out of memory" on failure. strdup(NULL) returns NULL without
 * failing; callers tell the cases apart by their argument. */
void *gbr_malloc(size_t n);
void *gbr_calloc(size_t n, size_t size);
void *gbr_realloc(void *p, size_t n);
char *gbr_strdup(const char *s);

/* gb_number_fixed (fixed decimals) is in common/number_format.h. */
/* An SVG coordinate: two decimals, trailing zeros trimmed, ASCII minus, clamped to
 * +-1e6 so that huge or infinite values cannot produce "inf". */
int gbr_coord(gb_buf *b, double v);
/* Append " name=\"v\"" with v as a coordinate. */
int gbr_attr(gb_buf *b, const char *name, double v);

/* Label the ticks t->value[0..n-1] (step t->step, 0 for log) in format fmt with unit
 * (may be NULL), filling label[], exponent, offset and title (see gb_ticks);
 * forced_exp != GB_EXPONENT_AUTO fixes the GB_TICKS_AUTO power of ten. */
void gbr_label_ticks(gb_ticks *t, gb_tick_format fmt, const char *unit, int forced_exp);
/* A unit for display: "^2" -> "²", "^-1" -> "⁻¹" (UTF-8 superscripts); NULL -> "". */
void gbr_pretty_unit(const char *unit, char *out, size_t cap);

/* 1..64 characters of [A-Za-z0-9_-]. */
int gbr_valid_id(const char *id);
/* Number of UTF-8 code points (for text-width estimates). */
size_t gbr_utf8_len(const char *s);

/* A PNG of width x height RGBA pixels (rows top down, 8 bits a sample; 1..65536 each)
 * appended to out as a "data:image/png;base64,..." URI (libpng, src/report/png.c). */
int gbr_png_data_uri(const unsigned char *rgba, size_t width, size_t height, gb_buf *out);
/* A figure of SVG markup made by the report code itself (trusted, not escaped), with an
 * id (unique, as for charts) and an optional caption, numbered as the charts are. */
int gbr_report_add_svg(gb_report *r, const char *id, const char *svg, const char *caption);

#endif
