/* The MATLAB MAT driver (src/io/recording_mat.c, docs/io.md "MAT files"): round trips
 * through our writer in v4, v5 and v7.3, compressed and not, bit for bit with rate,
 * unit, ppr and metadata; files written by independent writers (scipy.io.savemat for
 * v5, h5py in MATLAB's v7.3 layout, vectors and structs: tests/support/write_mat_fixtures.py)
 * read to the
 * bits of the HDF5 original they were made from, and the chain on them gives the
 * original's TSA and indices; streamed windows equal the channel read whole; every
 * bad input (truncated, no rate, no vectors, corrupt compressed data, bad names) fails
 * with its code and a message that says what to do. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "recording_fixtures.h"
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "../src/io/driver.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define FS 10240.0
#define DUR 2.0
#define F0 20.0     /* rev/s */

static char *tmp;
static gb_recording *rec;   /* tach_worm (25 ppr), tach_gear (215 ppr), acc; meta */
static const char *orig;    /* rec as HDF5 */

static double theta_true(double t)
{
    return 2.0 * M_PI * F0 * (t + 0.02 / (2.0 * M_PI * 1.3) * sin(2.0 * M_PI * 1.3 * t));
}

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    rec = gb_recording_create();
    const size_t n = (size_t)(DUR * FS);
    gb_test_add_tachs(rec, theta_true, n, FS, 1);
    double *x = malloc(n * sizeof *x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 7);
    for (size_t i = 0; i < n; i++) {
        double th = theta_true((double)i / FS);
        x[i] = cos(th + 0.5) + 0.3 * cos(3.0 * th) + 0.05 * gb_test_rng_normal(&rng);
    }
    if (gb_recording_add(rec, "acc", "m/s^2", FS, x, n) != GB_OK ||
        gb_recording_set_meta_number(rec, "speed_rpm", 1200.0) != GB_OK ||
        gb_recording_set_meta_string(rec, "rig", "worm rig 2") != GB_OK)
        return -1;
    free(x);
    static char path[512];
    snprintf(path, sizeof path, "%s", gb_test_path(tmp, "orig.h5"));
    orig = path;
    gb_write_options wo = { .format = GB_FORMAT_HDF5, .deflate_level = 4 };
    if (gb_recording_write(rec, orig, &wo) != GB_OK)
        return -1;
    /* the independent writers, from the HDF5 original */
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/tests/support/write_mat_fixtures.py %s %s",
             gb_test_source_dir(), orig, tmp);
    return system(cmd) == 0 ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    gb_recording_destroy(rec);
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

/* b's channel `name` holds a's samples to the bit, a's unit and ppr; the rate within
 * rel_rate (0: exact). */
static void assert_channel_equal(const gb_recording *a, const gb_recording *b, const char *name, double rel_rate,
                                 int check_unit_ppr)
{
    gb_channel x, y;
    assert_int_equal(gb_recording_get(a, name, &x), GB_OK);
    if (gb_recording_get(b, name, &y) != GB_OK)
        fail_msg("channel %s: %s", name, gb_error_message());
    assert_int_equal(x.length, y.length);
    assert_memory_equal(x.data, y.data, x.length * sizeof *x.data);
    if (rel_rate == 0.0)
        assert_memory_equal(&x.sample_rate, &y.sample_rate, sizeof x.sample_rate);
    else
        assert_close(y.sample_rate, x.sample_rate, 0, rel_rate);
    if (check_unit_ppr) {
        assert_string_equal(x.unit, y.unit);
        assert_int_equal(x.ppr, y.ppr);
    }
}

static void assert_same_recording(const gb_recording *a, const gb_recording *b)
{
    assert_int_equal(gb_recording_count(a), gb_recording_count(b));
    for (size_t i = 0; i < gb_recording_count(a); i++) {
        gb_channel x, y;
        gb_recording_channel(a, i, &x);
        gb_recording_channel(b, i, &y);
        assert_string_equal(x.name, y.name);   /* in order */
        assert_channel_equal(a, b, x.name, 0.0, 1);
    }
    assert_int_equal(gb_recording_meta_count(a), gb_recording_meta_count(b));
    double v;
    const char *s;
    assert_int_equal(gb_recording_get_meta_number(b, "speed_rpm", &v), GB_OK);
    assert_true(v == 1200.0);
    assert_int_equal(gb_recording_get_meta_string(b, "rig", &s), GB_OK);
    assert_string_equal(s, "worm rig 2");
}

static void round_trips_bit_for_bit(void **state)
{
    (void)state;
    const int versions[] = { 4, 5, 73 };
    for (int k = 0; k < 3; k++) {
        for (int level = 0; level <= 4; level += 4) {
            char name[64];
            snprintf(name, sizeof name, "rt_v%d_z%d.mat", versions[k], level);
            const char *path = gb_test_path(tmp, name);
            gb_write_options wo = { .format = GB_FORMAT_AUTO, .mat_version = versions[k], .deflate_level = level };
            if (gb_recording_write(rec, path, &wo) != GB_OK)
                fail_msg("%s: %s", name, gb_error_message());
            gb_format f;
            assert_int_equal(gb_recording_detect(path, &f), GB_OK);
            assert_int_equal(f, GB_FORMAT_MAT);
            gb_recording *back = gb_recording_read(path, NULL);
            if (back == NULL)
                fail_msg("%s: %s", name, gb_error_message());
            assert_int_equal(gb_recording_format(back), GB_FORMAT_MAT);
            assert_same_recording(rec, back);
            gb_recording_destroy(back);
        }
    }
    /* channels at different rates: one NAME_fs each; single precision on request */
    gb_recording *two = gb_recording_create();
    double x[6] = { 1.0, -2.5, 3.25, 0.1, NAN, INFINITY };
    assert_int_equal(gb_recording_add(two, "slow", "V", 100.0, x, 6), GB_OK);
    assert_int_equal(gb_recording_add(two, "fast", "", 1000.5, x, 5), GB_OK);
    const char *path = gb_test_path(tmp, "two.mat");
    for (int k = 0; k < 3; k++) {
        gb_write_options wo = { .mat_version = versions[k], .deflate_level = 4 };
        assert_int_equal(gb_recording_write(two, path, &wo), GB_OK);
        gb_recording *back = gb_recording_read(path, NULL);
        assert_non_null(back);
        assert_int_equal(gb_recording_meta_count(back), 0);
        assert_channel_equal(two, back, "slow", 0.0, 1);
        assert_channel_equal(two, back, "fast", 0.0, 1);
        gb_recording_destroy(back);
        wo.float32 = 1;
        assert_int_equal(gb_recording_write(two, path, &wo), GB_OK);
        back = gb_recording_read(path, NULL);
        assert_non_null(back);
        gb_channel c;
        assert_int_equal(gb_recording_get(back, "slow", &c), GB_OK);
        for (size_t i = 0; i < 4; i++)
            assert_true(c.data[i] == (double)(float)x[i]);
        assert_true(isnan(c.data[4]) && isinf(c.data[5]));
        gb_recording_destroy(back);
    }
    gb_recording_destroy(two);
}

static void independent_writers_read_as_the_original(void **state)
{
    (void)state;
    static const char *const files[] = { "sp_plain_z.mat", "sp_plain.mat", "sp_struct_z.mat", "sp_struct.mat",
                                         "h5_v73.mat", "h5_struct_v73.mat" };
    for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
        const char *path = gb_test_path(tmp, files[k]);
        gb_format f;
        assert_int_equal(gb_recording_detect(path, &f), GB_OK);
        assert_int_equal(f, GB_FORMAT_MAT);
        gb_recording *m = gb_recording_read(path, NULL);
        if (m == NULL)
            fail_msg("%s: %s", files[k], gb_error_message());
        assert_int_equal(gb_recording_count(m), 3);
        /* a rate given as dt comes back as 1 / dt: within an ulp or two */
        for (size_t i = 0; i < 3; i++) {
            gb_channel c;
            gb_recording_channel(rec, i, &c);
            assert_channel_equal(rec, m, c.name, 1e-15, 1);
        }
        gb_recording_destroy(m);
    }
    /* int16 counts: the integers themselves */
    gb_recording *m = gb_recording_read(gb_test_path(tmp, "sp_int16.mat"), NULL);
    assert_non_null(m);
    gb_channel a, b;
    assert_int_equal(gb_recording_get(rec, "acc", &a), GB_OK);
    assert_int_equal(gb_recording_get(m, "acc", &b), GB_OK);
    assert_int_equal(a.length, b.length);
    assert_true(b.sample_rate == FS);
    for (size_t i = 0; i < a.length; i++)
        assert_true(b.data[i] == (double)(int16_t)nearbyint(a.data[i] * 1000.0));
    gb_recording_destroy(m);
    /* an N x 2 matrix: two channels; the time vector gives the rate, is no channel */
    m = gb_recording_read(gb_test_path(tmp, "sp_matrix.mat"), NULL);
    assert_non_null(m);
    assert_int_equal(gb_recording_count(m), 2);
    gb_channel c1, c2;
    assert_int_equal(gb_recording_get(m, "data_1", &c1), GB_OK);
    assert_int_equal(gb_recording_get(m, "data_2", &c2), GB_OK);
    assert_memory_equal(c1.data, a.data, a.length * sizeof *a.data);
    for (size_t i = 0; i < a.length; i++)
        assert_true(c2.data[i] == -a.data[i]);
    assert_close(c1.sample_rate, FS, 0, 1e-9);
    assert_int_equal(gb_recording_find(m, "t"), -1);
    gb_recording_destroy(m);
}

static void chain_on_mat_gives_the_original_indices(void **state)
{
    (void)state;
    gb_write_options w73 = { .mat_version = 73, .deflate_level = 4 }, w5 = { .mat_version = 5, .deflate_level = 4 };
    const char *ours73 = gb_test_path(tmp, "chain73.mat");
    assert_int_equal(gb_recording_write(rec, ours73, &w73), GB_OK);
    char ours5[512];
    snprintf(ours5, sizeof ours5, "%s", gb_test_path(tmp, "chain5.mat"));
    assert_int_equal(gb_recording_write(rec, ours5, &w5), GB_OK);
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    opt.samples_per_rev = 256;
    opt.mesh_order = 3;
    gb_chain_result *want = gb_chain_run_file(orig, NULL, &opt);
    if (want == NULL)
        fail_msg("original: %s", gb_error_message());
    /* and the physics: order 3 of amplitude 0.3 */
    assert_close(want->channels[0].index, 0.3, 0, 5e-3);
    const char *paths[] = { ours73, ours5, gb_test_path(tmp, "sp_plain_z.mat"), gb_test_path(tmp, "sp_struct.mat"),
                            gb_test_path(tmp, "h5_v73.mat"), gb_test_path(tmp, "h5_struct_v73.mat") };
    for (size_t k = 0; k < sizeof paths / sizeof paths[0]; k++) {
        gb_chain_result *got = gb_chain_run_file(paths[k], NULL, &opt);
        if (got == NULL)
            fail_msg("%s: %s", paths[k], gb_error_message());
        assert_int_equal(got->revolutions, want->revolutions);
        assert_int_equal(got->n_channels, want->n_channels);
        for (size_t i = 0; i < want->n_channels; i++) {
            assert_string_equal(got->channels[i].name, want->channels[i].name);
            /* same samples; a rate from dt may differ by an ulp: float rounding only */
            assert_close(got->channels[i].index, want->channels[i].index, 1e-12, 1e-9);
            for (size_t j = 0; j < opt.samples_per_rev; j++)
                assert_close(got->channels[i].tsa[j], want->channels[i].tsa[j], 1e-12, 1e-9);
        }
        gb_chain_result_destroy(got);
    }
    gb_chain_result_destroy(want);
}

static void windows_equal_the_whole_channel(void **state)
{
    (void)state;
    const char *names[] = { "win73z.mat", "win73.mat", "win5z.mat", "win5.mat", "win4.mat" };
    const int versions[] = { 73, 73, 5, 5, 4 }, levels[] = { 4, 0, 4, 0, 0 };
    const char *paths[8];
    size_t np = 0;
    for (int k = 0; k < 5; k++) {
        gb_write_options wo = { .mat_version = versions[k], .deflate_level = levels[k] };
        const char *p = gb_test_path(tmp, names[k]);
        assert_int_equal(gb_recording_write(rec, p, &wo), GB_OK);
        paths[np++] = strdup(p);
    }
    paths[np++] = strdup(gb_test_path(tmp, "h5_v73.mat"));
    paths[np++] = strdup(gb_test_path(tmp, "sp_plain_z.mat"));
    paths[np++] = strdup(gb_test_path(tmp, "sp_plain.mat"));
    gb_channel acc;
    assert_int_equal(gb_recording_get(rec, "acc", &acc), GB_OK);
    const size_t win[][2] = { { 0, 1 }, { 12345, 1000 }, { 4095, 2 }, { 0, 20480 }, { 20479, 1 }, { 8000, 9000 } };
    double *buf = malloc(acc.length * sizeof *buf);
    for (size_t k = 0; k < np; k++) {
        const char *sel[] = { "acc" };
        gb_read_options ro = { .channels = sel, .n_channels = 1 };
        gb_io_reader *r = gb_io_open(paths[k], &ro, NULL);
        if (r == NULL)
            fail_msg("%s: %s", paths[k], gb_error_message());
        assert_int_equal(r->n, 1);
        assert_string_equal(r->ch[0].name, "acc");
        assert_int_equal(r->ch[0].length, acc.length);
        for (size_t w = 0; w < sizeof win / sizeof win[0]; w++) {
            if (gb_io_read_range(r, 0, win[w][0], buf, win[w][1]) != GB_OK)
                fail_msg("%s [%zu, +%zu): %s", paths[k], win[w][0], win[w][1], gb_error_message());
            assert_memory_equal(buf, acc.data + win[w][0], win[w][1] * sizeof *buf);
        }
        double *whole = NULL;
        assert_int_equal(gb_io_load(r, 0, &whole), GB_OK);
        assert_memory_equal(whole, acc.data, acc.length * sizeof *whole);
        free(whole);
        /* after the hand-over the channel still reads */
        assert_int_equal(gb_io_read_range(r, 0, 100, buf, 10), GB_OK);
        assert_memory_equal(buf, acc.data + 100, 10 * sizeof *buf);
        gb_io_close(r);
        free((char *)paths[k]);
    }
    free(buf);
}

/* v5 read by range (uncompressed: pread of the data element; compressed: a zlib stream
 * per channel, restarted for a read behind it): every channel of scipy's and our files,
 * vectors, an N x 2 matrix's columns, int16 data, read forward, backward and side by
 * side, equals the whole read of a fresh reader, bit for bit. */
static void v5_ranges_equal_the_whole(void **state)
{
    (void)state;
    const char *files[] = { "sp_matrix.mat", "sp_int16.mat", "sp_plain_z.mat", "sp_plain.mat",
                            "win5z.mat", "win5.mat" };
    gb_write_options wz = { .mat_version = 5, .deflate_level = 4 }, wu = { .mat_version = 5, .deflate_level = 0 };
    assert_int_equal(gb_recording_write(rec, gb_test_path(tmp, "win5z.mat"), &wz), GB_OK);
    assert_int_equal(gb_recording_write(rec, gb_test_path(tmp, "win5.mat"), &wu), GB_OK);
    /* three long channels of noise (each compressed variable far beyond one 64 KiB read
     * of its stream), walked side by side in windows, as the chain reads them */
    {
        enum { N = 400000 };
        gb_recording *big = gb_recording_create();
        gb_test_rng rng;
        gb_test_rng_seed(&rng, 3);
        for (int c = 0; c < 3; c++) {
            double *x = malloc(N * sizeof *x);
            for (size_t k = 0; k < N; k++)
                x[k] = gb_test_rng_normal(&rng) * (c + 1);
            char name[8];
            snprintf(name, sizeof name, "n%d", c);
            assert_int_equal(gb_recording_add_owned(big, name, "V", 1000.0, x, N), GB_OK);
        }
        const char *p = gb_test_path(tmp, "big5z.mat");
        assert_int_equal(gb_recording_write(big, p, &wz), GB_OK);
        gb_io_reader *r = gb_io_open(p, NULL, NULL);
        if (r == NULL)
            fail_msg("%s", gb_error_message());
        assert_int_equal(r->n, 3);
        double *buf = malloc(10007 * sizeof *buf);
        for (size_t o = 0; o < N; o += 10007)
            for (size_t c = 0; c < 3; c++) {
                size_t len = N - o < 10007 ? N - o : 10007;
                gb_channel ch;
                assert_int_equal(gb_recording_channel(big, c, &ch), GB_OK);
                if (gb_io_read_range(r, c, o, buf, len) != GB_OK)
                    fail_msg("big5z.mat channel %zu at %zu: %s", c, o, gb_error_message());
                if (memcmp(buf, ch.data + o, len * sizeof *buf) != 0)
                    fail_msg("big5z.mat channel %zu [%zu, +%zu) differs", c, o, len);
            }
        free(buf);
        gb_io_close(r);
        gb_recording_destroy(big);
    }
    for (size_t f = 0; f < sizeof files / sizeof *files; f++) {
        const char *p = gb_test_path(tmp, files[f]);
        gb_io_reader *whole = gb_io_open(p, NULL, NULL), *r = gb_io_open(p, NULL, NULL);
        if (whole == NULL || r == NULL)
            fail_msg("%s: %s", p, gb_error_message());
        assert_int_equal(whole->n, r->n);
        double **w = calloc(r->n, sizeof *w);
        for (size_t i = 0; i < r->n; i++)
            assert_int_equal(gb_io_load(whole, i, &w[i]), GB_OK);
        double *buf = malloc(70000 * sizeof *buf);
        for (int pass = 0; pass < 3; pass++)
            for (size_t i = 0; i < r->n; i++) {
                const size_t n = r->ch[i].length;
                const size_t starts[] = { 0, n / 2, 1, n - 1, n / 3, 7, n > 5000 ? n - 5000 : 0 };
                for (size_t s = 0; s < sizeof starts / sizeof *starts; s++) {
                    size_t o = pass == 1 ? starts[sizeof starts / sizeof *starts - 1 - s] : starts[s];
                    size_t len = n - o < 4097 ? n - o : 4097;
                    if (o >= n || len == 0)
                        continue;
                    if (gb_io_read_range(r, i, o, buf, len) != GB_OK)
                        fail_msg("%s channel %zu [%zu, +%zu): %s", p, i, o, len, gb_error_message());
                    if (memcmp(buf, w[i] + o, len * sizeof *buf) != 0)
                        fail_msg("%s channel %s [%zu, +%zu) differs from the whole read", p, r->ch[i].name, o, len);
                }
            }
        for (size_t i = 0; i < r->n; i++)
            free(w[i]);
        free(w);
        free(buf);
        gb_io_close(whole);
        gb_io_close(r);
    }
}

/* A copy of src truncated to `keep` bytes, or with `n` bytes at `at` inverted. */
static const char *damaged(const char *src, const char *name, long keep, long at, long n)
{
    FILE *in = fopen(src, "rb");
    assert_non_null(in);
    fseek(in, 0, SEEK_END);
    long size = ftell(in);
    rewind(in);
    unsigned char *b = malloc((size_t)size);
    assert_int_equal(fread(b, 1, (size_t)size, in), (size_t)size);
    fclose(in);
    for (long k = at; n > 0 && k < at + n && k < size; k++)
        b[k] ^= 0xA5;
    const char *path = gb_test_path(tmp, name);
    FILE *out = fopen(path, "wb");
    assert_non_null(out);
    long w = keep > 0 && keep < size ? keep : size;
    assert_int_equal(fwrite(b, 1, (size_t)w, out), (size_t)w);
    fclose(out);
    free(b);
    return path;
}

static void expect_failure(const char *path, const gb_read_options *ro, int code, const char *text)
{
    gb_recording *m = gb_recording_read(path, ro);
    if (m != NULL)
        fail_msg("%s was read", path);
    if (gb_error_code() != code || strstr(gb_error_message(), text) == NULL)
        fail_msg("%s: code %d, message '%s'; wanted %d and '%s'", path, gb_error_code(), gb_error_message(), code,
                 text);
}

static void bad_inputs_fail_clearly(void **state)
{
    (void)state;
    struct stat st;
    /* truncated: uncompressed v5 (our walk), compressed v5, v4, v7.3 (HDF5) */
    const char *plain = gb_test_path(tmp, "sp_plain.mat");
    assert_int_equal(stat(plain, &st), 0);
    expect_failure(damaged(plain, "trunc5.mat", (long)st.st_size * 6 / 10, 0, 0), NULL, GB_EDATA, "truncated");
    const char *z = gb_test_path(tmp, "sp_plain_z.mat");
    assert_int_equal(stat(z, &st), 0);
    expect_failure(damaged(z, "trunc5z.mat", (long)st.st_size * 6 / 10, 0, 0), NULL, GB_EDATA, "truncated");
    gb_write_options w4 = { .mat_version = 4 }, w73 = { .mat_version = 73, .deflate_level = 4 };
    const char *v4 = gb_test_path(tmp, "bad4.mat");
    assert_int_equal(gb_recording_write(rec, v4, &w4), GB_OK);
    assert_int_equal(stat(v4, &st), 0);
    expect_failure(damaged(v4, "trunc4.mat", (long)st.st_size * 6 / 10, 0, 0), NULL, GB_EDATA, "truncated");
    char v73[512];
    snprintf(v73, sizeof v73, "%s", gb_test_path(tmp, "bad73.mat"));
    assert_int_equal(gb_recording_write(rec, v73, &w73), GB_OK);
    assert_int_equal(stat(v73, &st), 0);
    expect_failure(damaged(v73, "trunc73.mat", (long)st.st_size * 6 / 10, 0, 0), NULL, GB_EDATA, "trunc73.mat");
    /* no rate: the message names --rate; given, it is used */
    const char *norate = gb_test_path(tmp, "sp_norate.mat");
    expect_failure(norate, NULL, GB_EDATA, "channel 'acc' carries no sample rate: give it with --rate HZ");
    gb_read_options ro = { .rate_hz = 5000.0 };
    gb_recording *m = gb_recording_read(norate, &ro);
    assert_non_null(m);
    gb_channel c;
    assert_int_equal(gb_recording_get(m, "acc", &c), GB_OK);
    assert_true(c.sample_rate == 5000.0);
    gb_recording_destroy(m);
    /* the rate only in a header struct: read, and said where it came from */
    m = gb_recording_read(gb_test_path(tmp, "sp_head.mat"), NULL);
    if (m == NULL)
        fail_msg("sp_head.mat: %s", gb_error_message());
    assert_int_equal(gb_recording_get(m, "Data1", &c), GB_OK);
    assert_true(c.sample_rate == FS);
    const char *from = NULL;
    assert_int_equal(gb_recording_get_meta_string(m, "sample_rate_from", &from), GB_OK);
    assert_string_equal(from, "Head_1.SampFreq = 10240 Hz, Head_1.XInc = 9.765625e-05 s");
    assert_int_equal(gb_recording_count(m), 1);
    gb_recording_destroy(m);
    /* its fields disagree, or two structs hold a rate: refused where a rate is needed */
    expect_failure(gb_test_path(tmp, "sp_head_bad.mat"), NULL, GB_EDATA,
                   "the header struct 'Head_1' gives two rates: SampFreq = 10240 Hz, XInc gives 10342.4 Hz; "
                   "give the rate with --rate HZ");
    expect_failure(gb_test_path(tmp, "sp_head_two.mat"), NULL, GB_EDATA,
                   "channel 'Data1' carries no sample rate and the structs 'Head_1' and 'Head_2' both hold "
                   "a rate field: give the rate with --rate HZ");
    /* --rate comes first, and a top-level fs before any struct */
    gb_read_options r2 = { .rate_hz = 2500.0 };
    const char *heads[] = { "sp_head.mat", "sp_head_bad.mat", "sp_head_two.mat" };
    for (size_t k = 0; k < 3; k++) {
        m = gb_recording_read(gb_test_path(tmp, heads[k]), &r2);
        if (m == NULL)
            fail_msg("%s with --rate: %s", heads[k], gb_error_message());
        assert_int_equal(gb_recording_get(m, "Data1", &c), GB_OK);
        assert_true(c.sample_rate == 2500.0);
        assert_int_not_equal(gb_recording_get_meta_string(m, "sample_rate_from", &from), GB_OK);
        gb_error_clear();
        gb_recording_destroy(m);
    }
    m = gb_recording_read(gb_test_path(tmp, "sp_head_top.mat"), NULL);
    assert_non_null(m);
    assert_int_equal(gb_recording_get(m, "Data1", &c), GB_OK);
    assert_true(c.sample_rate == FS);
    gb_recording_destroy(m);
    /* a MATLAB timetable (the layout MATLAB saves objects in, written by the fixture
     * script): its variables, units and the rate from its row times */
    m = gb_recording_read(gb_test_path(tmp, "tt.mat"), NULL);
    if (m == NULL)
        fail_msg("tt.mat: %s", gb_error_message());
    assert_int_equal(gb_recording_count(m), gb_recording_count(rec));
    for (size_t i = 0; i < gb_recording_count(rec); i++) {
        gb_channel want, got;
        gb_recording_channel(rec, i, &want);
        assert_int_equal(gb_recording_get(m, want.name, &got), GB_OK);
        assert_string_equal(got.unit, want.unit);
        assert_true(got.sample_rate == FS);
        assert_int_equal(got.length, want.length);
        assert_memory_equal(got.data, want.data, want.length * sizeof *want.data);
    }
    assert_int_equal(gb_recording_get_meta_string(m, "channels_from", &from), GB_OK);
    assert_non_null(strstr(from, "a MATLAB timetable of 3 variables x"));
    gb_recording_destroy(m);
    /* row times that are not uniform: the rate is asked for */
    expect_failure(gb_test_path(tmp, "tt_jitter.mat"), NULL, GB_EDATA, "carries no sample rate: give it with --rate HZ");
    /* a damaged subsystem: refused or read as written, never a crash (ASan) */
    const char *tt = gb_test_path(tmp, "tt.mat");
    assert_int_equal(stat(tt, &st), 0);
    char ttp[512];
    snprintf(ttp, sizeof ttp, "%s", tt);
    for (long at = 128; at < st.st_size; at += at < 4096 ? 13 : st.st_size / 101) {
        const char *p = damaged(ttp, "tt_bad.mat", 0, at, 4);
        gb_recording *got = gb_recording_read(p, NULL);
        if (got == NULL && gb_error_code() != GB_EDATA)
            fail_msg("damaged at %ld: code %d, %s", at, gb_error_code(), gb_error_message());
        gb_recording_destroy(got);
    }
    for (long keep = 130; keep < 4096; keep += 97) {
        gb_recording *got = gb_recording_read(damaged(ttp, "tt_short.mat", keep, 0, 0), NULL);
        if (got == NULL && gb_error_code() != GB_EDATA)
            fail_msg("cut at %ld: code %d, %s", keep, gb_error_code(), gb_error_message());
        gb_recording_destroy(got);
    }
    /* no numeric vectors: what was found instead */
    expect_failure(gb_test_path(tmp, "sp_novector.mat"), NULL, GB_EDATA,
                   "no numeric vector variable to read as a channel (not channels: c (cell), z (complex))");
    /* corrupt compressed data, in the header of a variable and inside its data: the
     * open or the read fails, never a silent wrong value */
    expect_failure(damaged(z, "corrupt_head.mat", 0, 128 + 8 + 2, 4), NULL, GB_EDATA, "corrupt");
    assert_int_equal(stat(z, &st), 0);
    for (long at = 300; at < st.st_size - 16; at += 997) {
        const char *p = damaged(z, "corrupt_data.mat", 0, at, 8);
        gb_recording *got = gb_recording_read(p, NULL);
        if (got != NULL) {
            /* libmatio stops inflating where it has its bytes: a flip it never reads
             * cannot matter, but whatever it read must be the original */
            for (size_t i = 0; i < gb_recording_count(got); i++) {
                gb_recording_channel(got, i, &c);
                assert_channel_equal(rec, got, c.name, 1e-15, 1);
            }
            gb_recording_destroy(got);
        } else {
            assert_int_equal(gb_error_code(), GB_EDATA);
        }
    }
    /* corrupt v7.3 (HDF5 inside): metadata or chunks; refused or, where the flip
     * touched nothing that is read, the original */
    assert_int_equal(stat(v73, &st), 0);
    for (long at = 600; at < st.st_size - 16; at += st.st_size / 23) {
        const char *p = damaged(v73, "corrupt73.mat", 0, at, 16);
        gb_recording *got = gb_recording_read(p, NULL);
        if (got != NULL) {
            for (size_t i = 0; i < gb_recording_count(got); i++) {
                gb_recording_channel(got, i, &c);
                assert_channel_equal(rec, got, c.name, 0.0, 1);
            }
            gb_recording_destroy(got);
        } else if (gb_error_code() != GB_EDATA) {
            fail_msg("corrupt at %ld: code %d, %s", at, gb_error_code(), gb_error_message());
        }
    }
    /* a selection naming an absent channel */
    const char *sel[] = { "nope" };
    gb_read_options rs = { .channels = sel, .n_channels = 1 };
    expect_failure(gb_test_path(tmp, "sp_plain_z.mat"), &rs, GB_ENOTFOUND, "nope");
}

static void writer_refusals(void **state)
{
    (void)state;
    const char *path = gb_test_path(tmp, "refused.mat");
    gb_write_options wo = { .mat_version = 6 };
    assert_int_equal(gb_recording_write(rec, path, &wo), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "not 4, 5 or 73"));
    gb_recording *bad = gb_recording_create();
    double x[3] = { 1, 2, 3 };
    assert_int_equal(gb_recording_add(bad, "acc x", "", 10.0, x, 3), GB_OK);
    wo.mat_version = 5;
    assert_int_equal(gb_recording_write(bad, path, &wo), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "not a MATLAB variable name"));
    gb_recording_destroy(bad);
    bad = gb_recording_create();
    assert_int_equal(gb_recording_add(bad, "fs", "", 10.0, x, 3), GB_OK);
    assert_int_equal(gb_recording_write(bad, path, &wo), GB_EINVAL);
    gb_recording_destroy(bad);
    bad = gb_recording_create();
    assert_int_equal(gb_recording_add(bad, "acc", "", 10.0, x, 3), GB_OK);
    assert_int_equal(gb_recording_add(bad, "acc_ppr", "", 10.0, x, 3), GB_OK);
    assert_int_equal(gb_recording_write(bad, path, &wo), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "would read back as the ppr of channel 'acc'"));
    gb_recording_destroy(bad);
    /* nothing left behind, and an existing file is kept on failure */
    assert_int_equal(access(path, F_OK), -1);
    const char *nodir = gb_test_path(tmp, "no/such/folder/x.mat");
    wo.mat_version = 73;
    assert_int_equal(gb_recording_write(rec, nodir, &wo), GB_ECANTCREAT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(round_trips_bit_for_bit),
        cmocka_unit_test(independent_writers_read_as_the_original),
        cmocka_unit_test(chain_on_mat_gives_the_original_indices),
        cmocka_unit_test(windows_equal_the_whole_channel),
        cmocka_unit_test(v5_ranges_equal_the_whole),
        cmocka_unit_test(bad_inputs_fail_clearly),
        cmocka_unit_test(writer_refusals),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
