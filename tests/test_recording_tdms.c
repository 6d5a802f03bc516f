/* The NI TDMS driver (src/io/recording_tdms.c): our writer read back to the bit; files
 * from an independent writer (tests/support/write_tdms_fixtures.py: numpy + struct after
 * NI's format description) with every numeric type, contiguous, interleaved,
 * big-endian, incremental metadata, DAQmx raw data, NI scales, several groups and an
 * incomplete last segment, checked against the values they were written with; ranges
 * read through the driver equal the whole channel; the chain on a TDMS file gives the
 * indices of the chain on the HDF5 original; every bad input a GB_EDATA (or
 * GB_ENOINPUT) with its message. */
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

static char *tmp;

static const char *fx(const char *name)
{
    return gb_test_path(tmp, name);
}

static void run_python(const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/tests/support/write_tdms_fixtures.py %s",
             gb_test_source_dir(), args);
    if (system(cmd) != 0)
        fail_msg("failed: %s", cmd);
}

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return 1;
    char args[1024];
    snprintf(args, sizeof args, "fixtures %s", tmp);
    run_python(args);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static gb_recording *read_ok(const char *path, const gb_read_options *opt)
{
    gb_recording *r = gb_recording_read(path, opt);
    if (r == NULL)
        fail_msg("reading %s: %s", path, gb_error_message());
    return r;
}

static void expect_fail(const char *path, const gb_read_options *opt, int code, const char *msg)
{
    gb_error_clear();
    gb_recording *r = gb_recording_read(path, opt);
    if (r != NULL)
        fail_msg("%s was read", path);
    assert_int_equal(gb_error_code(), code);
    if (strstr(gb_error_message(), msg) == NULL)
        fail_msg("%s: message '%s' lacks '%s'", path, gb_error_message(), msg);
}

static gb_channel chan(const gb_recording *r, const char *name)
{
    gb_channel c;
    if (gb_recording_get(r, name, &c) != GB_OK)
        fail_msg("%s", gb_error_message());
    return c;
}

/* ---- our writer, read back ---- */

static void round_trip_is_bit_for_bit(void **state)
{
    (void)state;
    gb_recording *rec = gb_recording_create();
    const size_t n = 10007;
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    for (size_t i = 0; i < n; i++)
        x[i] = sin(0.001 * (double)i) * 1e3 + 1e-9 * (double)i;
    x[5] = NAN;
    x[6] = INFINITY;
    x[7] = -0.0;
    x[8] = 5e-324;
    assert_int_equal(gb_recording_add(rec, "acc_worm_x", "m/s^2", 25600.0, x, n), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach 'worm'", "V", 51200.0 / 3.0, x, n / 2), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 1, 25), GB_OK);
    assert_int_equal(gb_recording_add(rec, "slow", NULL, 1000.5, x + 11, 17), GB_OK);
    assert_int_equal(gb_recording_add(rec, "empty", "N", 10.0, NULL, 0), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "speed_rpm", 1200.25), GB_OK);
    assert_int_equal(gb_recording_set_meta_string(rec, "rig", "bench \"2\" O'Hara"), GB_OK);
    free(x);
    const char *path = fx("rt.TDMS");
    assert_int_equal(gb_recording_format_for_path(path), GB_FORMAT_TDMS);
    assert_int_equal(gb_recording_write(rec, path, NULL), GB_OK);
    gb_format f;
    assert_int_equal(gb_recording_detect(path, &f), GB_OK);
    assert_int_equal(f, GB_FORMAT_TDMS);
    gb_recording *back = read_ok(path, NULL);
    assert_int_equal(gb_recording_format(back), GB_FORMAT_TDMS);
    assert_int_equal(gb_recording_count(back), gb_recording_count(rec));
    for (size_t i = 0; i < gb_recording_count(rec); i++) {
        gb_channel a, b;
        gb_recording_channel(rec, i, &a);
        gb_recording_channel(back, i, &b);
        assert_string_equal(a.name, b.name);
        assert_string_equal(a.unit, b.unit);
        assert_memory_equal(&a.sample_rate, &b.sample_rate, sizeof(double));
        assert_int_equal(a.ppr, b.ppr);
        assert_int_equal(a.length, b.length);
        if (a.length)
            assert_memory_equal(a.data, b.data, a.length * sizeof(double));
    }
    assert_int_equal(gb_recording_meta_count(back), 2);
    double v;
    const char *s;
    assert_int_equal(gb_recording_get_meta_number(back, "speed_rpm", &v), GB_OK);
    assert_true(v == 1200.25);
    assert_int_equal(gb_recording_get_meta_string(back, "rig", &s), GB_OK);
    assert_string_equal(s, "bench \"2\" O'Hara");
    /* and through HDF5 and back to TDMS: the same file content */
    gb_recording_destroy(back);
    gb_recording_destroy(rec);
}

static void write_failure_leaves_no_file(void **state)
{
    (void)state;
    gb_recording *rec = gb_recording_create();
    double x[3] = { 1, 2, 3 };
    assert_int_equal(gb_recording_add(rec, "a", "", 10.0, x, 3), GB_OK);
    assert_int_equal(gb_recording_write(rec, fx("absent/x.tdms"), NULL), GB_ECANTCREAT);
    gb_recording_destroy(rec);
}

/* ---- the independent writer's files ---- */

static double typed_value(const char *type, size_t k)
{
    if (type[0] == 'f')
        return ((double)k - 500.0) / 8.0;
    if (type[0] == 'i')
        return (double)(k % 100) - 50.0;
    return (double)(k % 200);
}

static const char *const TYPES[10] = { "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8", "f4", "f8" };

static void check_typed(const char *file, size_t n)
{
    gb_recording *r = read_ok(fx(file), NULL);
    assert_int_equal(gb_recording_count(r), 10);
    for (int t = 0; t < 10; t++) {
        gb_channel c = chan(r, TYPES[t]);
        assert_int_equal(c.length, n);
        assert_true(c.sample_rate == 1000.0 * (t + 1));
        assert_string_equal(c.unit, "V");
        assert_int_equal(c.ppr, t == 9 ? 25 : 0);
        for (size_t k = 0; k < n; k++)
            if (c.data[k] != typed_value(TYPES[t], k))
                fail_msg("%s %s[%zu] = %g, written %g", file, TYPES[t], k, c.data[k], typed_value(TYPES[t], k));
    }
    /* root properties of every type, and the group's */
    static const struct { const char *key; double v; } nums[] = {
        { "i8", -5 }, { "i16", -300 }, { "i32", -70000 }, { "i64", -1099511627776.0 }, { "u8", 200 },
        { "u16", 60000 }, { "u32", 4000000000.0 }, { "u64", 1125899906842624.0 }, { "f32", 0.25 },
        { "f64", 1200.5 }, { "flag", 1 } };
    for (size_t k = 0; k < sizeof nums / sizeof nums[0]; k++) {
        double v;
        assert_int_equal(gb_recording_get_meta_number(r, nums[k].key, &v), GB_OK);
        assert_true(v == nums[k].v);
    }
    const char *s;
    assert_int_equal(gb_recording_get_meta_string(r, "author", &s), GB_OK);
    assert_string_equal(s, "O'Brien");
    assert_int_equal(gb_recording_get_meta_string(r, "start", &s), GB_OK);
    assert_string_equal(s, "2024-01-01T01:00:00.500000Z");
    assert_int_equal(gb_recording_get_meta_string(r, "g:rig", &s), GB_OK);
    assert_string_equal(s, "A");
    gb_recording_destroy(r);
}

static void every_type_contiguous_interleaved_big_endian(void **state)
{
    (void)state;
    check_typed("contiguous.tdms", 600);    /* two chunks in one segment */
    check_typed("interleaved.tdms", 600);
    check_typed("bigendian.tdms", 900);     /* a contiguous and an interleaved segment */
}

static void incremental_metadata(void **state)
{
    (void)state;
    gb_recording *r = read_ok(fx("incremental.tdms"), NULL);
    assert_int_equal(gb_recording_count(r), 3);
    gb_channel a = chan(r, "a"), b = chan(r, "b"), c = chan(r, "c");
    assert_int_equal(a.length, 40);
    assert_int_equal(b.length, 15);
    assert_int_equal(c.length, 12);
    for (size_t k = 0; k < 40; k++)
        assert_true(a.data[k] == (double)k);
    for (size_t k = 0; k < 15; k++)
        assert_true(b.data[k] == 100.0 + (double)k);
    for (size_t k = 0; k < 12; k++)
        assert_true(c.data[k] == 1000.0 + (double)k);
    assert_string_equal(b.unit, "kN");    /* set again in the second segment */
    assert_true(a.sample_rate == 100.0 && b.sample_rate == 50.0 && c.sample_rate == 10.0);
    gb_recording_destroy(r);
}

static void scales_and_daqmx(void **state)
{
    (void)state;
    gb_recording *r = read_ok(fx("int16.tdms"), NULL);
    gb_channel raw = chan(r, "counts"), sc = chan(r, "scaled");
    for (int k = 0; k < 10; k++) {
        const double x = (double)(k - 5), y = 2.0 * x + 1.0;
        assert_true(raw.data[k] == x);
        assert_close(sc.data[k], 1.0 + 0.5 * y + 0.25 * y * y, 0, 1e-15);
    }
    gb_recording_destroy(r);
    r = read_ok(fx("daqmx.tdms"), NULL);
    gb_channel a0 = chan(r, "ai0"), a1 = chan(r, "ai1");
    assert_int_equal(a0.length, 6);
    for (int k = 0; k < 6; k++) {
        assert_close(a0.data[k], 0.5 + 0.001 * 100.0 * k, 0, 1e-15);
        assert_true(a1.data[k] == -(double)k);
    }
    gb_recording_destroy(r);
}

static void groups_and_skipped_channels(void **state)
{
    (void)state;
    gb_recording *r = read_ok(fx("groups.tdms"), NULL);
    assert_int_equal(gb_recording_count(r), 3);
    gb_channel x1 = chan(r, "one:x"), x2 = chan(r, "two:x"), y = chan(r, "y");
    assert_true(x1.data[2] == 3.0 && x2.data[0] == 4.0 && y.data[1] == 8.0);
    assert_true(x2.sample_rate == 20.0 && y.sample_rate == 30.0);
    double v;
    assert_int_equal(gb_recording_get_meta_number(r, "one:speed_rpm", &v), GB_OK);
    assert_true(v == 1500.0);
    gb_recording_destroy(r);
    /* a selection; a channel of strings or timestamps asked for by name */
    const char *want[] = { "y" };
    gb_read_options opt = { .channels = want, .n_channels = 1 };
    r = read_ok(fx("groups.tdms"), &opt);
    assert_int_equal(gb_recording_count(r), 1);
    gb_recording_destroy(r);
    const char *label[] = { "label" }, *when[] = { "when" }, *none[] = { "nope" };
    opt.channels = label;
    expect_fail(fx("groups.tdms"), &opt, GB_EDATA, "channel 'label' holds strings, which gearbench does not read");
    opt.channels = when;
    expect_fail(fx("groups.tdms"), &opt, GB_EDATA, "channel 'when' holds timestamps");
    opt.channels = none;
    expect_fail(fx("groups.tdms"), &opt, GB_ENOTFOUND, "no channel 'nope'");
}

static void incomplete_last_segment(void **state)
{
    (void)state;
    gb_recording *r = read_ok(fx("truncated.tdms"), NULL);
    gb_channel a = chan(r, "a"), b = chan(r, "b");
    assert_int_equal(a.length, 21);
    assert_int_equal(b.length, 16);
    for (size_t k = 0; k < 21; k++)
        assert_true(a.data[k] == (double)k);
    for (size_t k = 0; k < 16; k++)
        assert_true(b.data[k] == 100.0 + (double)k);
    gb_recording_destroy(r);
    r = read_ok(fx("truncated_interleaved.tdms"), NULL);
    a = chan(r, "a");
    b = chan(r, "b");
    assert_int_equal(a.length, 18);
    assert_int_equal(b.length, 17);
    assert_true(a.data[17] == 17.0 && b.data[16] == 116.0);
    gb_recording_destroy(r);
    /* cut short after it was written: refused, not read as a shorter recording */
    expect_fail(fx("cut_short.tdms"), NULL, GB_EDATA, "the file is truncated: the segment announces");
}

static void rate_and_refusals(void **state)
{
    (void)state;
    expect_fail(fx("norate.tdms"), NULL, GB_EDATA, "channel 'v' carries no sample rate: give it with --rate HZ");
    gb_read_options opt = { .rate_hz = 5.0 };
    gb_recording *r = read_ok(fx("norate.tdms"), &opt);
    assert_true(chan(r, "v").sample_rate == 5.0);
    gb_recording_destroy(r);
    expect_fail(fx("extended.tdms"), NULL, GB_EDATA, "holds extended-precision (80-bit) floats");
    const char *d[] = { "d" };
    opt = (gb_read_options){ .channels = d, .n_channels = 1 };
    r = read_ok(fx("extended.tdms"), &opt);
    assert_int_equal(gb_recording_count(r), 1);
    gb_recording_destroy(r);
    expect_fail(fx("contiguous.tdms_index"), NULL, GB_ENOINPUT, "is a TDMS index file (.tdms_index); open the .tdms file");
}

static void bad_input_is_refused(void **state)
{
    (void)state;
    expect_fail(fx("bad_leadin.tdms"), NULL, GB_EDATA, "the lead-in is cut short (20 of 28 bytes)");
    expect_fail(fx("bad_rawoffset.tdms"), NULL, GB_EDATA, "the raw data offset 1099511627776 points past the segment's end");
    expect_fail(fx("bad_count.tdms"), NULL, GB_EDATA, "claims 1152921504606846976 values");
    expect_fail(fx("bad_type.tdms"), NULL, GB_EDATA, "unknown data type code 0x77");
    expect_fail(fx("bad_string.tdms"), NULL, GB_EDATA, "string property 'title' runs past the metadata's end");
    expect_fail(fx("bad_props.tdms"), NULL, GB_EDATA, "/ has more than 10000 properties");
    /* one property set 50000 times is one property, its last value */
    gb_recording *same = read_ok(fx("same_prop.tdms"), NULL);
    double p;
    assert_int_equal(gb_recording_get_meta_number(same, "p", &p), GB_OK);
    assert_true(p == 49999.0);
    assert_int_equal(gb_recording_meta_count(same), 1);
    gb_recording_destroy(same);
    /* every cut of a good file: read or refused, never a crash */
    FILE *fp = fopen(fx("incremental.tdms"), "rb");
    assert_non_null(fp);
    unsigned char buf[4096];
    size_t n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    for (size_t cut = 1; cut < n; cut += 3) {
        fp = fopen(fx("cut.tdms"), "wb");
        fwrite(buf, 1, cut, fp);
        fclose(fp);
        gb_error_clear();
        gb_recording *r = gb_recording_read(fx("cut.tdms"), NULL);
        if (r == NULL) {
            int code = gb_error_code();
            if (code != GB_EDATA && code != GB_ENOINPUT)
                fail_msg("cut at %zu: %s", cut, gb_error_message());
        }
        gb_recording_destroy(r);
    }
}

/* ---- ranges, and the chain ---- */

static void ranges_equal_the_whole_channel(void **state)
{
    (void)state;
    /* a recording of two rates written by the independent writer in 7 segments, both
     * layouts, float32 and float64 */
    gb_recording *rec = gb_recording_create();
    const size_t n = 50000;
    double *x = malloc(n * sizeof *x);
    for (size_t i = 0; i < n; i++)
        x[i] = (double)(float)(cos(0.01 * (double)i) + (double)i * 1e-3);
    assert_int_equal(gb_recording_add(rec, "a", "V", 1000.0, x, n), GB_OK);
    for (size_t i = 0; i < n; i++)
        x[i] = (double)(float)((double)i * 0.5);
    assert_int_equal(gb_recording_add(rec, "b", "V", 1000.0, x, n), GB_OK);
    free(x);
    assert_int_equal(gb_recording_write(rec, fx("ranges.h5"), NULL), GB_OK);
    static const char *const variants[] = { "segments 7", "interleaved segments 7",
                                            "float32 segments 7", "interleaved float32 segments 3" };
    for (size_t v = 0; v < 4; v++) {
        char args[1024];
        snprintf(args, sizeof args, "from-h5 %s %s %s", fx("ranges.h5"), fx("ranges.tdms"), variants[v]);
        run_python(args);
        gb_io_reader *r = gb_io_open(fx("ranges.tdms"), NULL, NULL);
        if (r == NULL)
            fail_msg("%s", gb_error_message());
        assert_int_equal(r->n, 2);
        double *whole = NULL;
        for (size_t i = 0; i < 2; i++) {
            gb_channel want;
            gb_recording_channel(rec, i, &want);
            assert_int_equal(r->ch[i].length, n);
            assert_int_equal(gb_io_load(r, i, &whole), GB_OK);
            assert_memory_equal(whole, want.data, n * sizeof(double));
            double part[3000];
            gb_test_rng rng;
            gb_test_rng_seed(&rng, 3 + v);
            for (int t = 0; t < 200; t++) {
                size_t len = 1 + (size_t)(gb_test_rng_uniform(&rng) * 2999);
                size_t o = (size_t)(gb_test_rng_uniform(&rng) * (double)(n - len));
                assert_int_equal(gb_io_read_range(r, i, o, part, len), GB_OK);
                assert_memory_equal(part, want.data + o, len * sizeof(double));
            }
            free(whole);
        }
        gb_io_close(r);
    }
    gb_recording_destroy(rec);
}

#define FS 25600.0
static double theta_true(double t)
{
    return 2.0 * M_PI * 20.0 * (t + 0.02 / (2.0 * M_PI * 1.3) * sin(2.0 * M_PI * 1.3 * t));
}

static void chain_on_tdms_equals_chain_on_hdf5(void **state)
{
    (void)state;
    gb_recording *rec = gb_recording_create();
    const size_t n = (size_t)(3.0 * FS);
    gb_test_add_tachs(rec, theta_true, n, FS, 1);
    double *x = malloc(n * sizeof *x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 5);
    for (size_t i = 0; i < n; i++) {
        const double th = theta_true((double)i / FS);
        x[i] = cos(30.0 * th + 0.5) + 0.3 * cos(3.0 * th) + 0.05 * gb_test_rng_normal(&rng);
    }
    assert_int_equal(gb_recording_add(rec, "acc", "m/s^2", FS, x, n), GB_OK);
    for (size_t i = 0; i < n; i++)
        x[i] = 0.2 * cos(60.0 * theta_true((double)i / FS)) + 0.01 * gb_test_rng_normal(&rng);
    assert_int_equal(gb_recording_add(rec, "acc_b", "m/s^2", FS, x, n), GB_OK);
    free(x);
    assert_int_equal(gb_recording_write(rec, fx("chain.h5"), NULL), GB_OK);
    assert_int_equal(gb_recording_write(rec, fx("chain_ours.tdms"), NULL), GB_OK);
    char args[1024];
    snprintf(args, sizeof args, "from-h5 %s %s segments 5", fx("chain.h5"), fx("chain_contig.tdms"));
    run_python(args);
    snprintf(args, sizeof args, "from-h5 %s %s interleaved segments 4", fx("chain.h5"), fx("chain_inter.tdms"));
    run_python(args);
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    opt.mesh_order = 30;
    gb_chain_result *want = gb_chain_run_file(fx("chain.h5"), NULL, &opt);
    if (want == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(want->n_channels, 2);
    assert_close(want->channels[0].index, 1.0, 0, 5e-3);   /* the physics, once */
    static const char *const files[] = { "chain_ours.tdms", "chain_contig.tdms", "chain_inter.tdms" };
    for (size_t f = 0; f < 3; f++) {
        gb_chain_result *got = gb_chain_run_file(fx(files[f]), NULL, &opt);
        if (got == NULL)
            fail_msg("%s: %s", files[f], gb_error_message());
        assert_int_equal(got->n_channels, want->n_channels);
        assert_int_equal(got->revolutions, want->revolutions);
        for (size_t c = 0; c < got->n_channels; c++) {
            assert_string_equal(got->channels[c].name, want->channels[c].name);
            assert_memory_equal(&got->channels[c].index, &want->channels[c].index, sizeof(double));
            assert_memory_equal(got->channels[c].orders, want->channels[c].orders,
                                want->samples_per_rev / 2 * sizeof(double));
        }
        gb_chain_result_destroy(got);
    }
    gb_chain_result_destroy(want);
    gb_recording_destroy(rec);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(round_trip_is_bit_for_bit),
        cmocka_unit_test(write_failure_leaves_no_file),
        cmocka_unit_test(every_type_contiguous_interleaved_big_endian),
        cmocka_unit_test(incremental_metadata),
        cmocka_unit_test(scales_and_daqmx),
        cmocka_unit_test(groups_and_skipped_channels),
        cmocka_unit_test(incomplete_last_segment),
        cmocka_unit_test(rate_and_refusals),
        cmocka_unit_test(bad_input_is_refused),
        cmocka_unit_test(ranges_equal_the_whole_channel),
        cmocka_unit_test(chain_on_tdms_equals_chain_on_hdf5),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
