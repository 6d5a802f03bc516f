/* src/io/fletcher32.h — HDF5's Fletcher-32 checksum (not public).
 * The checksum HDF5's fletcher32 filter appends to every chunk of a dataset that has
 * it (H5_checksum_fletcher32 in HDF5's H5checksum.c), bit for bit: the data taken as
 * 16-bit words assembled big-endian (byte 2i high, byte 2i+1 low), an odd trailing
 * byte as a word with a zero low byte, both sums folded to 16 bits every 360 words,
 * result (sum2 << 16) | sum1. The filter stores it after the chunk's bytes as a
 * little-endian uint32; HDF5 also accepts gb_fletcher32_reversed (the value files of
 * HDF5 < 1.6.3 on little-endian machines hold). */
#ifndef GB_IO_FLETCHER32_H
#define GB_IO_FLETCHER32_H

#include <stddef.h>
#include <stdint.h>

/* The checksum of data[len] (len >= 0 bytes; data may be NULL when len is 0). Pure,
 * thread-safe; about 24 GB/s on one core of an AVX2 machine (bench/bench_fletcher32.c). */
uint32_t gb_fletcher32(const void *data, size_t len);

/* The byte-swapped-halves form HDF5 < 1.6.3 wrote on little-endian hosts. */
uint32_t gb_fletcher32_reversed(uint32_t sum);

/* HDF5's own loop, word by word: the reference the fast one is tested against. */
uint32_t gb_fletcher32_reference(const void *data, size_t len);

#endif
