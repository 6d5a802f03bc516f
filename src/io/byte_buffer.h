/* src/io/byte_buffer.h — a growing buffer of little-endian bytes, for the writers that
 * lay out a binary header or element in memory before it goes to the file (MAT v4, v5,
 * TDMS), and the samples they write as little-endian bytes. Not installed. A failed allocation sets `failed` and every later put is a
 * no-op, so a writer checks once at the end. A buffer may start on caller storage
 * ({ .p = array, .cap = sizeof array }) when what is put always fits. */
#ifndef GB_IO_BYTE_BUFFER_H
#define GB_IO_BYTE_BUFFER_H

#include <stddef.h>
#include <stdint.h>

typedef struct gb_io_bytes {
    unsigned char *p;
    size_t n, cap;
    int failed;
} gb_io_bytes;

/* n bytes of src appended (growing p by doubling from 256) */
void gb_io_bytes_put(gb_io_bytes *b, const void *src, size_t n);
void gb_io_bytes_u32(gb_io_bytes *b, uint32_t v);   /* little-endian */
void gb_io_bytes_u64(gb_io_bytes *b, uint64_t v);   /* little-endian */

/* out[k * 4 or 8] = x[0..k) as little-endian IEEE floats (each the nearest float, as the
 * HDF5 writer rounds) or doubles; returns the bytes written. */
size_t gb_io_le_samples(unsigned char *out, const double *x, size_t k, int float32);

#endif
