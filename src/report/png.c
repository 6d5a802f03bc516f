/* PNG images for the report pages, made with libpng in memory and embedded as base64
 * data URIs, so that a page with colour maps (docs/orders.md) stays one file. */
#include "report_internal.h"
#include "gearbench/error.h"

#include <png.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct mem_png {
    unsigned char *data;
    size_t len, cap;
    int failed;
} mem_png;

static void write_mem(png_structp png, png_bytep bytes, png_size_t n)
{
    mem_png *m = png_get_io_ptr(png);
    if (m->failed)
        return;
    if (m->len + n > m->cap) {
        size_t cap = m->cap ? m->cap : 4096;
        while (cap < m->len + n)
            cap *= 2;
        unsigned char *d = gbr_realloc(m->data, cap);
        if (d == NULL) {
            m->failed = 1;
            return;
        }
        m->data = d;
        m->cap = cap;
    }
    memcpy(m->data + m->len, bytes, n);
    m->len += n;
}

static void flush_mem(png_structp png)
{
    (void)png;
}

static int encode(const unsigned char *rgba, size_t width, size_t height, mem_png *m)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png != NULL ? png_create_info_struct(png) : NULL;
    if (png == NULL || info == NULL) {
        png_destroy_write_struct(&png, &info);
        return gb_error_set(GB_ENOMEM, "png: out of memory");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return gb_error_set(GB_ENOMEM, "png: libpng failed to encode a %zu x %zu image", width, height);
    }
    png_set_write_fn(png, m, write_mem, flush_mem);
    png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB_ALPHA,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (size_t y = 0; y < height; y++)
        png_write_row(png, (png_const_bytep)(rgba + y * width * 4));
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return m->failed ? gb_error_set(GB_ENOMEM, "png: out of memory") : GB_OK;
}

int gbr_png_data_uri(const unsigned char *rgba, size_t width, size_t height, gb_buf *out)
{
    if (rgba == NULL || out == NULL || width == 0 || height == 0 || width > (1u << 16) || height > (1u << 16))
        return gb_error_set(GB_EINVAL, "png: a %zu x %zu image", width, height);
    mem_png m = { NULL, 0, 0, 0 };
    int rc = encode(rgba, width, height, &m);
    if (rc == GB_OK) {
        static const char b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        gb_buf_append(out, "data:image/png;base64,");
        char quad[4];
        for (size_t i = 0; i < m.len; i += 3) {
            uint32_t v = (uint32_t)m.data[i] << 16;
            if (i + 1 < m.len)
                v |= (uint32_t)m.data[i + 1] << 8;
            if (i + 2 < m.len)
                v |= m.data[i + 2];
            quad[0] = b64[(v >> 18) & 63];
            quad[1] = b64[(v >> 12) & 63];
            quad[2] = i + 1 < m.len ? b64[(v >> 6) & 63] : '=';
            quad[3] = i + 2 < m.len ? b64[v & 63] : '=';
            gb_buf_append_n(out, quad, 4);
        }
        rc = out->status;
    }
    free(m.data);
    return rc;
}
