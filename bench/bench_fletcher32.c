/* bench_fletcher32: HDF5's Fletcher-32 as the HDF5 reader's direct chunk path computes
 * it (src/io/fletcher32.c) against HDF5's own word-by-word loop, on a 256 KiB buffer
 * (a chunk of 64 Ki float32 samples, the writer's chunk) and on 100 KiB (a deflated
 * one): GB/s, best of --repeat runs of about 0.2 s each; both must agree.
 * usage: bench_fletcher32 [--repeat N] */
#include "../src/io/fletcher32.h"
#include "bench_clock.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double rate(uint32_t (*f)(const void *, size_t), const unsigned char *buf, size_t n,
                   int repeat, uint32_t *sum)
{
    double best = 0.0;
    for (int r = 0; r < repeat; r++) {
        size_t iters = 0;
        uint32_t acc = 0;
        const double t0 = now();
        double t;
        do {
            for (int k = 0; k < 16; k++)
                acc ^= f(buf, n - (iters + (size_t)k) % 2);   /* even and odd lengths */
            iters += 16;
            t = now() - t0;
        } while (t < 0.2);
        const double gbs = (double)iters * (double)n / t * 1e-9;
        if (gbs > best)
            best = gbs;
        *sum = acc;
    }
    return best;
}

int main(int argc, char **argv)
{
    int repeat = 5;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) {
            repeat = atoi(argv[++i]);
        } else {
            fprintf(stderr, "usage: bench_fletcher32 [--repeat N]\n");
            return 64;
        }
    }
    if (repeat < 1)
        repeat = 1;
    static const size_t sizes[2] = { 262144, 102400 };
    unsigned char *buf = malloc(sizes[0] + 1);
    if (buf == NULL)
        return 1;
    uint64_t x = 0x9e3779b97f4a7c15u;
    for (size_t i = 0; i <= sizes[0]; i++) {
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        buf[i] = (unsigned char)(x >> 56);
    }
    int bad = 0;
    for (int s = 0; s < 2; s++) {
        uint32_t a, b;
        const double fast = rate(gb_fletcher32, buf, sizes[s], repeat, &a);
        const double ref = rate(gb_fletcher32_reference, buf, sizes[s], repeat, &b);
        printf("fletcher32 %6zu B: %6.2f GB/s (HDF5's loop %5.2f GB/s, %.1fx)%s\n", sizes[s], fast, ref,
               fast / ref, a == b ? "" : "  MISMATCH");
        bad |= a != b;
    }
    free(buf);
    return bad;
}
