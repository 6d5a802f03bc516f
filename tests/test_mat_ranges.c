/* MAT v4 variables, the rows of k x N v5 matrices and v5 struct fields read by range
 * (src/io/recording_mat.c, v5_range; docs/io.md "MAT files" and "Memory"): files
 * written by scipy.io.savemat (format='4', v5 with and without compression; k x N and
 * N x k matrices, int16, float32, uint8, row and column vectors, v5 structs with their
 * data field first and last:
 * tests/support/write_mat_ranges.py) read, range by range, to the bits scipy.io.loadmat
 * gives: channels walked side by side in windows that straddle the readers' pieces and
 * the row blocks, backward, at random, and whole. A corrupt compressed matrix fails its
 * row reads with GB_EDATA. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "../src/io/driver.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *tmp;

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/tests/support/write_mat_ranges.py %s", gb_test_source_dir(),
             tmp);
    return system(cmd) == 0 ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

/* loadmat's values of channel `name` of `file` (write_mat_ranges.py) */
static double *expected(const char *file, const char *name, size_t n)
{
    char leaf[256];
    snprintf(leaf, sizeof leaf, "%s.%s.f64", file, name);
    FILE *fp = fopen(gb_test_path(tmp, leaf), "rb");
    assert_non_null(fp);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    assert_int_equal(fread(x, sizeof *x, n, fp), n);
    fclose(fp);
    return x;
}

/* file's channels from channels.txt, in its order */
static size_t listed(const char *file, char names[][32], size_t *lens, size_t cap)
{
    FILE *fp = fopen(gb_test_path(tmp, "channels.txt"), "r");
    assert_non_null(fp);
    char f[64], nm[32];
    size_t len, n = 0;
    while (fscanf(fp, "%63s %31s %zu", f, nm, &len) == 3)
        if (strcmp(f, file) == 0 && n < cap) {
            snprintf(names[n], 32, "%s", nm);
            lens[n++] = len;
        }
    fclose(fp);
    return n;
}

static void check_range(gb_io_reader *r, size_t i, const double *want, size_t o, size_t len, const char *file)
{
    static double buf[300000];
    assert_true(len <= sizeof buf / sizeof *buf);
    if (gb_io_read_range(r, i, o, buf, len) != GB_OK)
        fail_msg("%s %s [%zu, +%zu): %s", file, r->ch[i].name, o, len, gb_error_message());
    if (memcmp(buf, want + o, len * sizeof *buf) != 0)
        fail_msg("%s %s [%zu, +%zu) differs from loadmat's values", file, r->ch[i].name, o, len);
}

static void ranges_equal_loadmat(void **state)
{
    (void)state;
    const char *files[] = { "r4.mat", "r5.mat", "r5z.mat" };
    for (size_t f = 0; f < 3; f++) {
        char names[32][32];
        size_t lens[32];
        const size_t n = listed(files[f], names, lens, 32);
        assert_int_equal(n, f == 0 ? 16 : 18);
        const char *p = gb_test_path(tmp, files[f]);
        gb_io_reader *r = gb_io_open(p, NULL, NULL);
        if (r == NULL)
            fail_msg("%s: %s", p, gb_error_message());
        assert_int_equal(r->n, n);
        double *want[32];
        size_t idx[32];
        for (size_t c = 0; c < n; c++) {
            want[c] = expected(files[f], names[c], lens[c]);
            idx[c] = SIZE_MAX;
            for (size_t i = 0; i < r->n; i++)
                if (strcmp(r->ch[i].name, names[c]) == 0)
                    idx[c] = i;
            if (idx[c] == SIZE_MAX)
                fail_msg("%s: no channel %s", files[f], names[c]);
            assert_int_equal(r->ch[idx[c]].length, lens[c]);
        }
        /* the structs' own rate, unit and ppr (v5) */
        for (size_t i = 0; i < r->n; i++) {
            if (strcmp(r->ch[i].name, "sa") == 0) {
                assert_true(r->ch[i].sample_rate == 500.0);
                assert_string_equal(r->ch[i].unit, "m/s^2");
                assert_int_equal(r->ch[i].ppr, 25);
            } else if (strcmp(r->ch[i].name, "sb") == 0) {
                assert_true(r->ch[i].sample_rate == 500.0);
                assert_string_equal(r->ch[i].unit, "V");
                assert_int_equal(r->ch[i].ppr, 60);
            } else {
                assert_true(r->ch[i].sample_rate == 1000.0);
            }
        }
        /* side by side, forward, in windows of 65536 + 17 (as the chain walks them) */
        const size_t W = 65553;
        for (size_t o = 0; o < 800001; o += W)
            for (size_t c = 0; c < n; c++)
                if (o < lens[c])
                    check_range(r, idx[c], want[c], o, lens[c] - o < W ? lens[c] - o : W, files[f]);
        /* backward, each channel alone */
        for (size_t c = 0; c < n; c++)
            for (size_t e = lens[c]; e > 0;) {
                size_t len = e < 40000 ? e : 40000;
                check_range(r, idx[c], want[c], e - len, len, files[f]);
                e -= len;
            }
        /* at random: single samples, block edges, long spans */
        uint64_t s = 0x9e3779b97f4a7c15ull;
        for (int k = 0; k < 300; k++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const size_t c = (size_t)(s >> 33) % n;
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const size_t o = (size_t)(s >> 33) % lens[c];
            const size_t lmax = lens[c] - o, len = k % 3 == 0 ? 1 : k % 3 == 1 ? (lmax < 3 ? lmax : 3)
                                                                    : (lmax < 200000 ? lmax : 200000);
            check_range(r, idx[c], want[c], o, len, files[f]);
        }
        /* whole (the load path) */
        for (size_t c = 0; c < n; c++) {
            double *w = NULL;
            assert_int_equal(gb_io_load(r, idx[c], &w), GB_OK);
            assert_memory_equal(w, want[c], lens[c] * sizeof *w);
            free(w);
            check_range(r, idx[c], want[c], lens[c] - 1, 1, files[f]);
            free(want[c]);
        }
        gb_io_close(r);
    }
}

/* r5z.mat with bytes inverted in the middle of its first variable (rows, compressed):
 * it opens (the header inflates), and reading its rows to the end fails with GB_EDATA */
static void corrupt_rows_fail(void **state)
{
    (void)state;
    const char *src = gb_test_path(tmp, "r5z.mat");
    FILE *in = fopen(src, "rb");
    assert_non_null(in);
    fseek(in, 0, SEEK_END);
    long size = ftell(in);
    rewind(in);
    unsigned char *b = malloc((size_t)size);
    assert_int_equal(fread(b, 1, (size_t)size, in), (size_t)size);
    fclose(in);
    const uint32_t type = b[128] | b[129] << 8 | b[130] << 16 | (uint32_t)b[131] << 24;
    const uint32_t nb = b[132] | b[133] << 8 | b[134] << 16 | (uint32_t)b[135] << 24;
    assert_int_equal(type, 15);     /* miCOMPRESSED */
    for (uint32_t k = 0; k < 64; k++)
        b[128 + 8 + nb / 2 + k] ^= 0xA5;
    char path[1024];
    snprintf(path, sizeof path, "%s", gb_test_path(tmp, "r5z_bad.mat"));
    FILE *out = fopen(path, "wb");
    assert_non_null(out);
    assert_int_equal(fwrite(b, 1, (size_t)size, out), (size_t)size);
    fclose(out);
    free(b);
    const char *sel[] = { "rows_3" };
    gb_read_options ro = { .channels = sel, .n_channels = 1 };
    gb_io_reader *r = gb_io_open(path, &ro, NULL);
    if (r == NULL)
        fail_msg("%s: %s", path, gb_error_message());
    const size_t n = r->ch[0].length;
    double *buf = malloc(n * sizeof *buf);
    int rc = GB_OK;
    for (size_t o = 0; rc == GB_OK && o < n; o += 65536)
        rc = gb_io_read_range(r, 0, o, buf, n - o < 65536 ? n - o : 65536);
    assert_int_equal(rc, GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "corrupt"));
    free(buf);
    gb_io_close(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ranges_equal_loadmat),
        cmocka_unit_test(corrupt_rows_fail),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
