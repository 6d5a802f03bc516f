/* gb_chain_run_file and the channel stream behind it (src/io/recording_stream.c, the
 * HDF5 reader's range reads): a recording written in every layout a file may have
 * (the writer's float32 and float64, uncompressed, chunks smaller than the resampler's
 * block, not chunked, a checksum filter that the direct path leaves to H5Dread) must
 * give, bit for bit, what gb_recording_read + gb_chain_run gives; any window of a
 * streamed channel must equal the channel read whole; and a NaN, a corrupt chunk, an
 * absent channel or file fail with the in-memory path's code and message. */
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
#include "gearbench/tach.h"
#include "../src/io/recording_stream.h"

#include <hdf5/serial/hdf5.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0
#define DUR 4.0
#define F0 20.0     /* rev/s */

static char *tmp;
static gb_recording *rec;   /* tach_worm (25 ppr), tach_gear (215 ppr), acc, acc_b, acc_slow */

static double theta_true(double t)
{
    return 2.0 * M_PI * F0 * (t + 0.03 / (2.0 * M_PI * 1.3) * sin(2.0 * M_PI * 1.3 * t));
}

static gb_recording *make_recording(void)
{
    gb_recording *r = gb_recording_create();
    assert_non_null(r);
    const size_t n = (size_t)(DUR * FS);
    gb_test_add_tachs(r, theta_true, n, FS, 1);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 11);
    for (size_t i = 0; i < n; i++) {
        double th_i = theta_true((double)i / FS);
        x[i] = cos(th_i + 0.5) + 0.3 * cos(3.0 * th_i) + 0.05 * gb_test_rng_normal(&rng);
    }
    assert_int_equal(gb_recording_add(r, "acc", "m/s2", FS, x, n), GB_OK);
    /* a large offset with a small ripple: the resampler's per-block offsets at work */
    for (size_t i = 0; i < n; i++)
        x[i] = 200.0 + 1e-3 * cos(2.0 * theta_true((double)i / FS)) + 1e-4 * gb_test_rng_normal(&rng);
    assert_int_equal(gb_recording_add(r, "acc_b", "N", FS, x, n), GB_OK);
    for (size_t i = 0; i < n / 2; i++)
        x[i] = cos(theta_true(2.0 * (double)i / FS));
    assert_int_equal(gb_recording_add(r, "acc_slow", "", FS / 2.0, x, n / 2), GB_OK);
    /* the other reference kinds, with a ppr attribute (so not processed by default):
     * the edge times of tach_worm and its shaft angle, in encoder counts */
    gb_channel tw;
    assert_int_equal(gb_recording_get(r, "tach_worm", &tw), GB_OK);
    gb_tach_options to;
    gb_tach_options_init(&to, 25);
    gb_tach *t = gb_tach_from_pulses(tw.data, tw.length, FS, &to);
    assert_non_null(t);
    assert_int_equal(gb_recording_add(r, "edges_worm", "s", 1.0, gb_tach_edge_times(t),
                                      gb_tach_edge_count(t)), GB_OK);
    assert_int_equal(gb_recording_set_ppr(r, gb_recording_count(r) - 1, 25), GB_OK);
    gb_tach_destroy(t);
    for (size_t i = 0; i < n; i++)
        x[i] = theta_true((double)i / FS) * 1000.0 / (2.0 * M_PI);
    assert_int_equal(gb_recording_add(r, "angle_worm", "counts", FS, x, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(r, gb_recording_count(r) - 1, 50), GB_OK);
    free(x);
    return r;
}

static int setup(void **state)
{
    (void)state;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    tmp = gb_test_tmpdir();
    rec = make_recording();
    return tmp == NULL || rec == NULL;
}

static int teardown(void **state)
{
    (void)state;
    gb_recording_destroy(rec);
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

typedef enum {
    LAY_WRITER_F32,     /* gb_recording_write, float32: shuffle + deflate, 64 Ki chunks */
    LAY_WRITER_F64,     /* the same in float64 */
    LAY_UNCOMPRESSED,   /* gb_recording_write with deflate 0: chunked, no filter */
    LAY_SMALL_CHUNKS,   /* float32, 1000-sample chunks, deflate only: blocks span chunks */
    LAY_CONTIGUOUS,     /* float64, not chunked: read by H5Dread in pieces */
    LAY_FLETCHER,       /* float32, shuffle + deflate + fletcher32: H5Dread chunk by chunk */
    N_LAYOUTS
} layout;

static const char *const LAYOUT_NAME[N_LAYOUTS] = { "writer float32", "writer float64", "uncompressed",
                                                    "small chunks", "contiguous", "fletcher32" };

/* r as a gearbench-recording at path in layout `lay` (the hand-made ones through the
 * HDF5 API, as another program would write them) */
static void write_layout(const gb_recording *r, const char *path, layout lay)
{
    if (lay <= LAY_UNCOMPRESSED) {
        gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = lay != LAY_WRITER_F64,
                                .deflate_level = lay == LAY_UNCOMPRESSED ? 0 : -1 };
        assert_int_equal(gb_recording_write(r, path, &wo), GB_OK);
        return;
    }
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(f >= 0);
    gb_test_h5_string_attr(f, "format", "gearbench-recording");
    int version = 1;
    gb_test_h5_number_attr(f, "version", H5T_STD_I32LE, H5T_NATIVE_INT, &version);
    hid_t g = H5Gcreate2(f, "channels", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(g >= 0);
    for (size_t i = 0; i < gb_recording_count(r); i++) {
        gb_channel ch;
        assert_int_equal(gb_recording_channel(r, i, &ch), GB_OK);
        hsize_t n = ch.length, c = lay == LAY_SMALL_CHUNKS ? 1000 : 4096;
        if (c > n)
            c = n;   /* a chunk no larger than the dataset (the edge list) */
        hid_t space = H5Screate_simple(1, &n, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
        if (lay != LAY_CONTIGUOUS)
            H5Pset_chunk(dcpl, 1, &c);
        if (lay == LAY_FLETCHER)
            H5Pset_shuffle(dcpl);
        if (lay != LAY_CONTIGUOUS)
            H5Pset_deflate(dcpl, 1);
        if (lay == LAY_FLETCHER)
            H5Pset_fletcher32(dcpl);
        hid_t d = H5Dcreate2(g, ch.name, lay == LAY_CONTIGUOUS ? H5T_IEEE_F64LE : H5T_IEEE_F32LE, space,
                             H5P_DEFAULT, dcpl, H5P_DEFAULT);
        assert_true(d >= 0);
        assert_true(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, ch.data) >= 0);
        gb_test_h5_number_attr(d, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &ch.sample_rate);
        gb_test_h5_string_attr(d, "unit", ch.unit);
        if (ch.ppr > 0)
            gb_test_h5_number_attr(d, "ppr", H5T_STD_I32LE, H5T_NATIVE_INT, &ch.ppr);
        H5Dclose(d);
        H5Pclose(dcpl);
        H5Sclose(space);
    }
    H5Gclose(g);
    assert_true(H5Fclose(f) >= 0);
}

static const char *layout_path(layout lay)
{
    static char name[64];
    snprintf(name, sizeof name, "layout%d.h5", (int)lay);
    return gb_test_path(tmp, name);
}

/* the same result to the bit: angle grid, TSAs, orders, indices, units */
static void assert_same_result(const gb_chain_result *a, const gb_chain_result *b, int angle)
{
    assert_int_equal(a->revolutions, b->revolutions);
    assert_int_equal(a->n_channels, b->n_channels);
    const size_t S = a->samples_per_rev, n_out = a->revolutions * S;
    assert_memory_equal(a->t_query, b->t_query, n_out * sizeof *a->t_query);
    assert_memory_equal(&a->mean_rpm, &b->mean_rpm, sizeof a->mean_rpm);
    assert_memory_equal(&a->first_edge_s, &b->first_edge_s, sizeof a->first_edge_s);
    assert_memory_equal(&a->last_edge_s, &b->last_edge_s, sizeof a->last_edge_s);
    assert_memory_equal(&a->min_rpm, &b->min_rpm, sizeof a->min_rpm);
    assert_memory_equal(&a->max_rpm, &b->max_rpm, sizeof a->max_rpm);
    for (size_t i = 0; i < a->n_channels; i++) {
        assert_string_equal(a->channels[i].name, b->channels[i].name);
        assert_string_equal(a->channels[i].unit, b->channels[i].unit);
        assert_memory_equal(a->channels[i].tsa, b->channels[i].tsa, S * sizeof(double));
        assert_memory_equal(a->channels[i].orders, b->channels[i].orders, S / 2 * sizeof(double));
        assert_memory_equal(&a->channels[i].index, &b->channels[i].index, sizeof(double));
        if (angle)
            assert_memory_equal(a->channels[i].angle, b->channels[i].angle, n_out * sizeof(double));
    }
}

static void chain_file_equals_chain_in_memory(void **state)
{
    (void)state;
    for (int lay = 0; lay < N_LAYOUTS; lay++) {
        const char *path = layout_path((layout)lay);
        write_layout(rec, path, (layout)lay);
        for (int variant = 0; variant < 6; variant++) {
            gb_chain_options opt;
            gb_chain_options_init(&opt);
            opt.tach = "tach_worm";
            const char *some[] = { "acc_slow", "acc" };
            if (variant == 1) {            /* named channels, another S and order */
                opt.channels = some;
                opt.n_channels = 2;
                opt.samples_per_rev = 512;
                opt.mesh_order = 3;
            } else if (variant == 2) {     /* the angle-domain signals kept */
                opt.keep_angle_signals = 1;
            } else if (variant == 3) {     /* part of the recording */
                opt.from_s = 0.7;
                opt.to_s = 3.1;
                opt.samples_per_rev = 256;
            } else if (variant == 4) {     /* an edge list as the reference */
                opt.tach = "edges_worm";
                opt.tach_source = GB_TACH_EDGES;
                opt.channels = some;
                opt.n_channels = 2;
                opt.from_s = 1.0;
            } else if (variant == 5) {     /* an encoder angle as the reference */
                opt.tach = "angle_worm";
                opt.tach_source = GB_TACH_ANGLE;
                opt.counts_per_rev = 1000.0;
                opt.to_s = 3.0;
                opt.keep_angle_signals = 1;
            }
            gb_recording *read = gb_recording_read(path, NULL);
            assert_non_null(read);
            gb_chain_result *want = gb_chain_run(read, &opt);
            gb_recording_destroy(read);
            gb_chain_result *got = gb_chain_run_file(path, NULL, &opt);
            if (want == NULL || got == NULL)
                fail_msg("%s, variant %d: %s", LAYOUT_NAME[lay], variant, gb_error_message());
            assert_int_equal(got->n_channels, variant == 1 || variant == 4 ? 2 : 3);
            assert_same_result(want, got, variant == 2 || variant == 5);
            if (variant >= 3) {
                /* the span's revolutions, of every reference kind */
                assert_true(got->first_edge_s >= opt.from_s && got->last_edge_s <= opt.to_s);
                assert_true(got->first_edge_s < opt.from_s + 0.05 + 1e-3);
                assert_close(got->channels[variant == 4 ? 1 : 0].index, 1.0, 0, 3e-3);
            }
            if (lay == LAY_WRITER_F64 && variant == 0) {
                /* and the physics: the order-1 amplitude 1, order 3 0.3 */
                assert_close(got->channels[0].index, 1.0, 0, 3e-3);
                assert_close(got->channels[0].orders[3], 0.3, 0, 5e-3);
                assert_close(got->channels[1].orders[2], 1e-3, 0, 5e-3);
            }
            gb_chain_result_destroy(want);
            gb_chain_result_destroy(got);
        }
    }
}

/* Random windows of every streamed channel, forward with overlaps as the resampler
 * asks, and now and then a jump back or ahead: each equals the channel read whole. */
static void windows_equal_the_whole_channel(void **state)
{
    (void)state;
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 5);
    for (int lay = 0; lay < N_LAYOUTS; lay++) {
        const char *path = layout_path((layout)lay);
        write_layout(rec, path, (layout)lay);
        gb_recording *whole = gb_recording_read(path, NULL);
        gb_recording_stream *s = gb_recording_stream_open(path, NULL);
        assert_non_null(whole);
        assert_non_null(s);
        assert_int_equal(gb_recording_stream_format(s), GB_FORMAT_HDF5);
        assert_int_equal(gb_recording_stream_count(s), gb_recording_count(whole));
        for (size_t i = 0; i < gb_recording_count(whole); i++) {
            gb_channel ref, info;
            gb_recording_channel(whole, i, &ref);
            assert_int_equal(gb_recording_stream_channel(s, i, &info), GB_OK);
            assert_string_equal(info.name, ref.name);
            assert_string_equal(info.unit, ref.unit);
            assert_int_equal(info.ppr, ref.ppr);
            assert_int_equal(info.length, ref.length);
            assert_null(info.data);   /* not read until asked */
            gb_sample_source src;
            assert_int_equal(gb_recording_stream_source(s, i, &src), GB_OK);
            assert_null(src.data);
            assert_int_equal(src.length, ref.length);
            size_t a = 0;
            for (int k = 0; k < 400; k++) {
                double u = gb_test_rng_uniform(&rng);
                size_t span = 1 + (size_t)(gb_test_rng_uniform(&rng) * (k % 50 == 7 ? 70000.0 : 2100.0));
                if (u < 0.05)
                    a = (size_t)(gb_test_rng_uniform(&rng) * (double)ref.length);   /* a jump */
                else
                    a += (size_t)(gb_test_rng_uniform(&rng) * 1900.0);
                if (a >= ref.length)
                    a = ref.length - 1;
                size_t b = a + span < ref.length ? a + span : ref.length;
                const double *w = src.window(src.ctx, a, b);
                if (w == NULL)
                    fail_msg("%s: %s", LAYOUT_NAME[lay], gb_error_message());
                assert_memory_equal(w, ref.data + a, (b - a) * sizeof *w);
            }
            /* the whole channel in memory: the same, and the source then serves it */
            const double *all = gb_recording_stream_load(s, i);
            assert_non_null(all);
            assert_memory_equal(all, ref.data, ref.length * sizeof *all);
            assert_int_equal(gb_recording_stream_source(s, i, &src), GB_OK);
            assert_ptr_equal(src.data, all);
        }
        gb_recording_stream_close(s);
        gb_recording_destroy(whole);
    }
}

/* The acc channel of a float32 file with a NaN at sample k, or with chunk 1 of acc
 * replaced by bytes that are no deflate stream. */
static void write_with_fault(const char *path, int corrupt, size_t k)
{
    gb_recording *r = gb_recording_create();
    assert_non_null(r);
    for (size_t i = 0; i < gb_recording_count(rec); i++) {
        gb_channel ch;
        gb_recording_channel(rec, i, &ch);
        assert_int_equal(gb_recording_add(r, ch.name, ch.unit, ch.sample_rate, ch.data, ch.length), GB_OK);
        assert_int_equal(gb_recording_set_ppr(r, i, ch.ppr), GB_OK);
    }
    if (!corrupt) {
        gb_channel acc;
        assert_int_equal(gb_recording_get(r, "acc", &acc), GB_OK);
        ((double *)acc.data)[k] = NAN;
    }
    gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = 1, .deflate_level = -1 };
    assert_int_equal(gb_recording_write(r, path, &wo), GB_OK);
    gb_recording_destroy(r);
    if (corrupt) {
        hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
        hid_t d = H5Dopen2(f, "/channels/acc", H5P_DEFAULT);
        assert_true(d >= 0);
        unsigned char junk[600];
        for (size_t i = 0; i < sizeof junk; i++)
            junk[i] = (unsigned char)(i * 37u + 11u);
        hsize_t off = 65536;   /* the second of two chunks */
        herr_t w = H5Dwrite_chunk(d, H5P_DEFAULT, 0, &off, sizeof junk, junk);
        if (w < 0)
            H5Eprint2(H5E_DEFAULT, stderr);
        assert_true(w >= 0);
        H5Dclose(d);
        assert_true(H5Fclose(f) >= 0);
    }
}

/* what gb_recording_read + gb_chain_run says about path (code and message) */
static int in_memory_error(const char *path, const gb_chain_options *opt, char *msg, size_t cap)
{
    gb_recording *r = gb_recording_read(path, NULL);
    gb_chain_result *res = r != NULL ? gb_chain_run(r, opt) : NULL;
    assert_null(res);
    int code = gb_error_code();
    snprintf(msg, cap, "%s", gb_error_message());
    gb_recording_destroy(r);
    return code;
}

static void faults_fail_as_in_memory(void **state)
{
    (void)state;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    char want[1024];
    /* a NaN in a streamed channel, early (before the first block reads), in the middle,
     * and in the last samples no block reads */
    const size_t where[] = { 3, 50000, (size_t)(DUR * FS) - 2 };
    for (int w = 0; w < 3; w++) {
        const char *path = gb_test_path(tmp, "nan.h5");
        write_with_fault(path, 0, where[w]);
        int code = in_memory_error(path, &opt, want, sizeof want);
        assert_int_equal(code, GB_EDATA);
        assert_null(gb_chain_run_file(path, NULL, &opt));
        assert_int_equal(gb_error_code(), GB_EDATA);
        assert_string_equal(gb_error_message(), want);
        assert_non_null(strstr(want, "channel 'acc'"));
        assert_non_null(strstr(want, "NaN"));
    }
    /* a corrupt chunk: GB_EDATA naming the file and the channel, once */
    const char *bad = gb_test_path(tmp, "corrupt.h5");
    write_with_fault(bad, 1, 0);
    assert_null(gb_recording_read(bad, NULL));
    snprintf(want, sizeof want, "%s", gb_error_message());
    assert_null(gb_chain_run_file(bad, NULL, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_string_equal(gb_error_message(), want);
    /* junk with no valid Fletcher-32 after it: the checksum names the samples */
    assert_non_null(strstr(want, "channel 'acc', samples 65536-"));
    assert_non_null(strstr(want, "checksum mismatch: the file is corrupt"));
    /* ... and unnoticed when the chain does not use that channel */
    const char *others[] = { "acc_b" };
    opt.channels = others;
    opt.n_channels = 1;
    gb_chain_result *res = gb_chain_run_file(bad, NULL, &opt);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    gb_chain_result_destroy(res);
}

static void bad_requests_fail_with_their_code(void **state)
{
    (void)state;
    const char *path = layout_path(LAY_WRITER_F32);
    write_layout(rec, path, LAY_WRITER_F32);
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    assert_null(gb_chain_run_file(gb_test_path(tmp, "absent.h5"), NULL, &opt));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    assert_null(gb_chain_run_file(NULL, NULL, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    /* the read's selection belongs to the chain */
    const char *sel[] = { "acc" };
    gb_read_options ro = { .channels = sel, .n_channels = 1 };
    assert_null(gb_chain_run_file(path, &ro, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    /* an absent tach or channel: GB_ENOTFOUND naming it and listing what there is */
    opt.tach = "tach_nope";
    assert_null(gb_chain_run_file(path, NULL, &opt));
    assert_int_equal(gb_error_code(), GB_ENOTFOUND);
    assert_non_null(strstr(gb_error_message(), "tach_nope"));
    assert_non_null(strstr(gb_error_message(), "acc_slow"));
    opt.tach = "tach_worm";
    const char *absent[] = { "acc", "acc_nope" };
    opt.channels = absent;
    opt.n_channels = 2;
    assert_null(gb_chain_run_file(path, NULL, &opt));
    assert_int_equal(gb_error_code(), GB_ENOTFOUND);
    assert_non_null(strstr(gb_error_message(), "acc_nope"));
    const char *twice[] = { "acc", "acc" };
    opt.channels = twice;
    assert_null(gb_chain_run_file(path, NULL, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "listed twice"));
    /* a CSV recording goes through the in-memory path: the same result */
    opt.channels = NULL;
    opt.n_channels = 0;
    const char *csv = gb_test_path(tmp, "rec.csv");
    gb_recording *one = gb_recording_create();
    const char *keep[] = { "tach_worm", "acc", "acc_b" };
    for (size_t i = 0; i < 3; i++) {
        gb_channel ch;
        assert_int_equal(gb_recording_get(rec, keep[i], &ch), GB_OK);
        assert_int_equal(gb_recording_add(one, ch.name, ch.unit, ch.sample_rate, ch.data, ch.length), GB_OK);
        assert_int_equal(gb_recording_set_ppr(one, i, ch.ppr), GB_OK);
    }
    assert_int_equal(gb_recording_write(one, csv, NULL), GB_OK);
    gb_recording_destroy(one);
    gb_recording *read = gb_recording_read(csv, NULL);
    assert_non_null(read);
    gb_chain_result *want = gb_chain_run(read, &opt), *got = gb_chain_run_file(csv, NULL, &opt);
    gb_recording_destroy(read);
    if (want == NULL || got == NULL)
        fail_msg("%s", gb_error_message());
    assert_same_result(want, got, 0);
    gb_chain_result_destroy(want);
    gb_chain_result_destroy(got);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(chain_file_equals_chain_in_memory),
        cmocka_unit_test(windows_equal_the_whole_channel),
        cmocka_unit_test(faults_fail_as_in_memory),
        cmocka_unit_test(bad_requests_fail_with_their_code),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
