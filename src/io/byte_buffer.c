/* A growing buffer of little-endian bytes (byte_buffer.h). */
#include "byte_buffer.h"

#include <stdlib.h>
#include <string.h>

void gb_io_bytes_put(gb_io_bytes *b, const void *src, size_t n)
{
    if (b->failed || n == 0)
        return;
    if (n > SIZE_MAX - b->n) {
        b->failed = 1;
        return;
    }
    if (b->n + n > b->cap) {
        size_t c = b->cap ? b->cap : 256;
        while (c < b->n + n) {
            if (c > SIZE_MAX / 2) {
                b->failed = 1;
                return;
            }
            c *= 2;
        }
        unsigned char *q = realloc(b->p, c);
        if (q == NULL) {
            b->failed = 1;
            return;
        }
        b->p = q;
        b->cap = c;
    }
    memcpy(b->p + b->n, src, n);
    b->n += n;
}

void gb_io_bytes_u32(gb_io_bytes *b, uint32_t v)
{
    unsigned char x[4] = { (unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                           (unsigned char)(v >> 24) };
    gb_io_bytes_put(b, x, 4);
}

void gb_io_bytes_u64(gb_io_bytes *b, uint64_t v)
{
    gb_io_bytes_u32(b, (uint32_t)v);
    gb_io_bytes_u32(b, (uint32_t)(v >> 32));
}

size_t gb_io_le_samples(unsigned char *out, const double *x, size_t k, int float32)
{
    for (size_t j = 0; j < k; j++) {
        if (float32) {
            float f = (float)x[j];
            uint32_t u;
            memcpy(&u, &f, 4);
            for (int b = 0; b < 4; b++)
                out[4 * j + b] = (unsigned char)(u >> (8 * b));
        } else {
            uint64_t u;
            memcpy(&u, &x[j], 8);
            for (int b = 0; b < 8; b++)
                out[8 * j + b] = (unsigned char)(u >> (8 * b));
        }
    }
    return k * (float32 ? 4 : 8);
}
