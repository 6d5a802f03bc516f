/* The pieces every map page draws with (svg_map.h): the colour scale, a frame, text,
 * lines, images and a frame's axes. */
#include "svg_map.h"

#include "report_internal.h"

#include <math.h>
#include <stdio.h>

void gbr_viridis(double t, unsigned char *rgb)
{
    static const unsigned char v[9][3] = { { 68, 1, 84 },    { 71, 45, 123 },  { 59, 82, 139 },
                                           { 44, 114, 142 }, { 33, 145, 140 }, { 40, 174, 128 },
                                           { 94, 201, 98 },  { 173, 220, 48 }, { 253, 231, 37 } };
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    double x = t * 8.0;
    int i = (int)x;
    if (i > 7)
        i = 7;
    double f = x - i;
    for (int k = 0; k < 3; k++)
        rgb[k] = (unsigned char)floor(v[i][k] + f * (v[i + 1][k] - v[i][k]) + 0.5);
}

double gbr_frame_x(const gbr_frame *f, double x)
{
    return f->x0 + (x - f->lo_x) / (f->hi_x - f->lo_x) * (f->x1 - f->x0);
}

double gbr_frame_y(const gbr_frame *f, double y)
{
    return f->y1 - (y - f->lo_y) / (f->hi_y - f->lo_y) * (f->y1 - f->y0);
}

void gbr_svg_text(gb_buf *b, double x, double y, const char *anchor, const char *extra, const char *s)
{
    gb_buf_append(b, "<text");
    gbr_attr(b, "x", x);
    gbr_attr(b, "y", y);
    gb_buf_printf(b, " text-anchor=\"%s\" font-size=\"12\"%s>", anchor, extra ? extra : "");
    gb_buf_append_html(b, s);
    gb_buf_append(b, "</text>");
}

void gbr_svg_line(gb_buf *b, double x1, double y1, double x2, double y2, const char *style)
{
    gb_buf_append(b, "<line");
    gbr_attr(b, "x1", x1);
    gbr_attr(b, "y1", y1);
    gbr_attr(b, "x2", x2);
    gbr_attr(b, "y2", y2);
    gb_buf_printf(b, " %s/>", style);
}

void gbr_svg_image(gb_buf *b, double x, double y, double w, double h, const char *uri,
                   const char *extra)
{
    gb_buf_append(b, "<image");
    gbr_attr(b, "x", x);
    gbr_attr(b, "y", y);
    gbr_attr(b, "width", w);
    gbr_attr(b, "height", h);
    gb_buf_printf(b, " preserveAspectRatio=\"none\" style=\"image-rendering:pixelated\"%s href=\"",
                  extra != NULL ? extra : "");
    gb_buf_append(b, uri);
    gb_buf_append(b, "\"/>");
}

int gbr_frame_axes(gb_buf *b, const gbr_frame *f, size_t nx, const char *x_unit, const char *x_title,
                   double x_title_dy, size_t ny, const char *y_unit, const char *y_title,
                   double y_title_x)
{
    gb_ticks tx, ty;
    int rc = gb_ticks_linear(f->lo_x, f->hi_x, 0.0, nx, 0, GB_TICKS_AUTO, x_unit, &tx);
    if (rc == GB_OK)
        rc = gb_ticks_linear(f->lo_y, f->hi_y, 0.0, ny, 0, GB_TICKS_AUTO, y_unit, &ty);
    if (rc != GB_OK)
        return rc;
    gb_buf_append(b, "<rect");
    gbr_attr(b, "x", f->x0);
    gbr_attr(b, "y", f->y0);
    gbr_attr(b, "width", f->x1 - f->x0);
    gbr_attr(b, "height", f->y1 - f->y0);
    gb_buf_append(b, " fill=\"none\" stroke=\"#333\"/>");
    for (size_t i = 0; i < tx.n; i++) {
        double x = gbr_frame_x(f, tx.value[i]);
        gbr_svg_line(b, x, f->y1, x, f->y1 + 5, "stroke=\"#333\"");
        gbr_svg_text(b, x, f->y1 + 18, "middle", NULL, tx.label[i]);
    }
    for (size_t i = 0; i < ty.n; i++) {
        double y = gbr_frame_y(f, ty.value[i]);
        gbr_svg_line(b, f->x0 - 5, y, f->x0, y, "stroke=\"#333\"");
        gbr_svg_text(b, f->x0 - 8, y + 4, "end", NULL, ty.label[i]);
    }
    char title[200];
    snprintf(title, sizeof title, "%s %s", x_title, tx.title);
    gbr_svg_text(b, 0.5 * (f->x0 + f->x1), f->y1 + x_title_dy, "middle", NULL, title);
    snprintf(title, sizeof title, "%s %s", y_title, ty.title);
    gb_buf_printf(b, "<g transform=\"translate(%d %d) rotate(-90)\">", (int)y_title_x,
                  (int)(0.5 * (f->y0 + f->y1)));
    gbr_svg_text(b, 0, 0, "middle", NULL, title);
    gb_buf_append(b, "</g>");
    return GB_OK;
}

int gbr_db_colour_bar(gb_buf *b, double bx, double bw, double y0, double y1, double db_range,
                      double amax, const char *unit, double title_x)
{
    char u[64], title[160], num[40];
    gb_format_unit(unit, u, sizeof u);
    snprintf(title, sizeof title, "dB re %s %s peak", gb_format_number(amax, 4, num, sizeof num), u);
    unsigned char bar[256 * 4];
    for (int i = 0; i < 256; i++) {
        gbr_viridis(1.0 - i / 255.0, bar + 4 * i);
        bar[4 * i + 3] = 255;
    }
    gb_buf uri = GB_BUF_INIT;
    int rc = gbr_png_data_uri(bar, 1, 256, &uri);
    if (rc == GB_OK) {
        gbr_svg_image(b, bx, y0, bw, y1 - y0, uri.data, NULL);
        for (int db = 0; db <= (int)db_range; db += 10) {
            double y = y0 + db / db_range * (y1 - y0);
            char lab[16];
            snprintf(lab, sizeof lab, db == 0 ? "0" : "\xe2\x88\x92%d", db);
            gbr_svg_line(b, bx + bw, y, bx + bw + 4, y, "stroke=\"#333\"");
            gbr_svg_text(b, bx + bw + 7, y + 4, "start", NULL, lab);
        }
        gb_buf_printf(b, "<g transform=\"translate(%d %d) rotate(-90)\">", (int)title_x,
                      (int)(0.5 * (y0 + y1)));
        gbr_svg_text(b, 0, 0, "middle", NULL, title);
        gb_buf_append(b, "</g>");
    }
    gb_buf_free(&uri);
    return rc;
}
