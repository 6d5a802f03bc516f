/* HDF5's Fletcher-32 (see fletcher32.h), fast. HDF5 runs, per block of n <= 360
 * 16-bit words w[0..n), sum1 += w[i]; sum2 += sum1 (uint32, wrapping), then folds both
 * to 16 bits. Unrolled, a block adds A = sum_i w[i] to sum1 and n * sum1 + B, with
 * B = sum_i (n - i) w[i], to sum2: the same uint32 values, since both are the same
 * polynomial taken mod 2^32. A and B are computed lane-wise with adds only, which gcc
 * vectorises (block_sums); the folds stay where HDF5 has them, so the
 * result is HDF5's bit for bit (including its 0 / 0xffff ambiguity). */
#include "fletcher32.h"

enum { BLOCK = 360 };

static inline uint32_t fold(uint32_t s)
{
    return (s & 0xffff) + (s >> 16);
}

uint32_t gb_fletcher32_reference(const void *data_, size_t len_)
{
    const uint8_t *data = data_;
    size_t len = len_ / 2;
    uint32_t sum1 = 0, sum2 = 0;
    while (len) {
        size_t tlen = len > BLOCK ? BLOCK : len;
        len -= tlen;
        do {
            sum1 += (uint32_t)(((uint16_t)data[0]) << 8) | ((uint16_t)data[1]);
            data += 2;
            sum2 += sum1;
        } while (--tlen);
        sum1 = fold(sum1);
        sum2 = fold(sum2);
    }
    if (len_ % 2) {
        sum1 += (uint32_t)(((uint16_t)*data) << 8);
        sum2 += sum1;
        sum1 = fold(sum1);
        sum2 = fold(sum2);
    }
    sum1 = fold(sum1);
    sum2 = fold(sum2);
    return (sum2 << 16) | sum1;
}

enum { LANES = 16 };

/* A = sum w[i], B = sum (n - i) w[i] over the n words at p (uint32, wrapping), with
 * n = LANES * steps. Lane l sums the words i = LANES t + l: va[l] = sum_t w, and vb[l]
 * (va added after each step's words) = sum_t (steps - t) w; since
 * n - i = LANES (steps - t) - l, B = LANES sum vb - sum l va.
 * Adds only, one load per step: gcc keeps va and vb in two vector registers each
 * (the AVX2 clone: 11 instructions per 32 bytes). Adding va to vb before the words
 * instead made gcc keep a second copy of va and load every word twice (half as fast). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static void block_sums(const uint8_t *restrict p, uint32_t steps, uint32_t *a_out, uint32_t *b_out)
{
    uint32_t va[LANES] = { 0 }, vb[LANES] = { 0 };
    for (uint32_t t = 0; t < steps; t++) {
        const uint8_t *q = p + 2 * LANES * (size_t)t;
        for (int l = 0; l < LANES; l++) {
            va[l] += (uint32_t)q[2 * l] << 8 | (uint32_t)q[2 * l + 1];
            vb[l] += va[l];
        }
    }
    uint32_t a = 0, b = 0;
    for (int l = 0; l < LANES; l++) {
        a += va[l];
        b += LANES * vb[l] - (uint32_t)l * va[l];
    }
    *a_out = a;
    *b_out = b;
}

uint32_t gb_fletcher32(const void *data_, size_t len_)
{
    const uint8_t *data = data_;
    size_t len = len_ / 2;
    uint32_t sum1 = 0, sum2 = 0;
    while (len) {
        const uint32_t n = len > BLOCK ? BLOCK : (uint32_t)len;
        const uint32_t steps = n / LANES;
        uint32_t a, b;
        block_sums(data, steps, &a, &b);
        sum2 += LANES * steps * sum1 + b;
        sum1 += a;
        data += 2 * LANES * (size_t)steps;
        /* the block's last n % LANES words (360 = 22 LANES + 8) */
        for (uint32_t i = LANES * steps; i < n; i++, data += 2) {
            sum1 += (uint32_t)data[0] << 8 | (uint32_t)data[1];
            sum2 += sum1;
        }
        len -= n;
        sum1 = fold(sum1);
        sum2 = fold(sum2);
    }
    if (len_ % 2) {
        sum1 += (uint32_t)(((uint16_t)*data) << 8);
        sum2 += sum1;
        sum1 = fold(sum1);
        sum2 = fold(sum2);
    }
    sum1 = fold(sum1);
    sum2 = fold(sum2);
    return (sum2 << 16) | sum1;
}

uint32_t gb_fletcher32_reversed(uint32_t sum)
{
    /* HDF5 swaps bytes 0,1 and 2,3 of the value as it lies in a little-endian memory:
     * the two bytes of each 16-bit half */
    return ((sum & 0x00ff00ffu) << 8) | ((sum >> 8) & 0x00ff00ffu);
}
