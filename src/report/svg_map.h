/* The pieces every map page draws with (src/report/svg_map.c): the viridis colour
 * scale of the map images, a plot frame and its data range, SVG text, lines and
 * embedded images, and a frame's axes. Used by the order-map pages
 * (ordermap_write.c), the Campbell diagram over a bench map (campbell_bench.c) and
 * the validation report's check-3 maps (runup_report.c). */
#ifndef GB_REPORT_SVG_MAP_H
#define GB_REPORT_SVG_MAP_H

#include "gearbench/report.h"

/* t in [0, 1] (clamped) -> rgb[3]: viridis, perceptually uniform and readable in grey,
 * at nine points linearly between */
void gbr_viridis(double t, unsigned char *rgb);

typedef struct gbr_frame {   /* the plot's box in SVG units and its data range */
    double x0, x1, y0, y1;
    double lo_x, hi_x, lo_y, hi_y;
} gbr_frame;

/* data x (left to right) and y (bottom to top) to SVG coordinates */
double gbr_frame_x(const gbr_frame *f, double x);
double gbr_frame_y(const gbr_frame *f, double y);

/* <text> of font size 12, escaped; extra: more attributes (" fill=..."), may be NULL */
void gbr_svg_text(gb_buf *b, double x, double y, const char *anchor, const char *extra, const char *s);
/* <line> with style's attributes */
void gbr_svg_line(gb_buf *b, double x1, double y1, double x2, double y2, const char *style);
/* <image> of a data: URI stretched over the box, pixels kept square-edged; extra may be NULL */
void gbr_svg_image(gb_buf *b, double x, double y, double w, double h, const char *uri,
                   const char *extra);

/* The frame's outline, about nx and ny linear ticks with their labels, the x title
 * "X_TITLE (unit)" x_title_dy below the frame and the y title turned along the left
 * side at x = y_title_x. Units may be NULL. Returns GB_OK or the ticks' error. */
int gbr_frame_axes(gb_buf *b, const gbr_frame *f, size_t nx, const char *x_unit, const char *x_title,
                   double x_title_dy, size_t ny, const char *y_unit, const char *y_title,
                   double y_title_x);

/* The dB colour bar beside a map: viridis from 0 dB (top, y0) down to -db_range (y1)
 * at x = bx, bw wide, labelled every 10 dB, with the title "dB re AMAX UNIT peak" turned
 * at x = title_x. */
int gbr_db_colour_bar(gb_buf *b, double bx, double bw, double y0, double y1, double db_range,
                      double amax, const char *unit, double title_x);

#endif
