/* The UFF dataset 58/58b driver (src/io/recording_uff58.c): files from an independent
 * writer (tests/support/write_uff58_fixtures.py, numpy by the published record layout:
 * ASCII single 6E13.5 and double 4E20.12, 58b little and big endian, several datasets
 * mixed with 151/164/2411 headers and complex FRFs, CR LF lines, Fortran notations) give
 * the synthesised values within what their digits carry; gearbench's own writer round-
 * trips exactly in binary and to 13 significant digits in ASCII; a range read equals the
 * channel read whole; the chain's indices from a UFF file equal those from the HDF5
 * original; and every bad input is GB_EDATA with its message. */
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
#include "../src/io/driver.h"

#include <hdf5/serial/hdf5.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *tmp;   /* the fixtures and every file written here */

/* SIGNALS of the fixtures script: A sin(2 pi f i / fs + phi) + c */
static const double SIG[4][4] = {
    { 1.5, 50.0, 0.25, 0.1 },
    { -0.02, 123.0, 1.0, 0.0 },
    { 2.5e4, 7.0, -0.5, -300.0 },
    { 3e-6, 333.0, 2.0, 1e-6 },
};

static double sig(int k, size_t i, double fs)
{
    return SIG[k][0] * sin(2.0 * M_PI * SIG[k][1] * (double)i / fs + SIG[k][2]) + SIG[k][3];
}

static const char *fx(const char *name)
{
    return gb_test_path(tmp, name);
}

static void run_script(const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s/tests/support/write_uff58_fixtures.py' %s",
             gb_test_source_dir(), args);
    assert_int_equal(system(cmd), 0);
}

static int setup(void **state)
{
    (void)state;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return 1;
    char args[1024];
    snprintf(args, sizeof args, "'%s'", tmp);
    run_script(args);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static gb_recording *read_ok(const char *path)
{
    gb_recording *r = gb_recording_read(path, NULL);
    if (r == NULL)
        fail_msg("%s: %s", path, gb_error_message());
    assert_int_equal(gb_recording_format(r), GB_FORMAT_UFF58);
    return r;
}

/* channel `name`: rate, length, unit, and every value within rel * amplitude of signal k */
static void check_channel(const gb_recording *r, const char *name, const char *unit, double fs,
                          size_t n, int k, double rel)
{
    gb_channel c;
    if (gb_recording_get(r, name, &c) != GB_OK)
        fail_msg("%s", gb_error_message());
    assert_string_equal(c.unit, unit);
    assert_memory_equal(&c.sample_rate, &fs, sizeof fs);
    assert_int_equal(c.length, n);
    assert_int_equal(c.ppr, 0);
    const double amp = fabs(SIG[k][0]) + fabs(SIG[k][3]);
    for (size_t i = 0; i < n; i++)
        assert_close(c.data[i], sig(k, i, fs), rel * amp, 0);
}

static void meta_is(const gb_recording *r, const char *key, double want)
{
    double v;
    if (gb_recording_get_meta_number(r, key, &v) != GB_OK)
        fail_msg("meta '%s': %s", key, gb_error_message());
    assert_close(v, want, 0, 0);
}

static void independent_writer_ascii(void **state)
{
    (void)state;
    /* 6E13.5: 6 significant digits, rounding <= 5e-6 of the value */
    gb_recording *r = read_ok(fx("single_ascii.uff"));
    assert_int_equal(gb_recording_count(r), 2);
    check_channel(r, "acc_x", "m/s^2", 2048.0, 1000, 0, 5e-6);
    check_channel(r, "acc_y", "g", 2048.0, 1000, 1, 5e-6);
    meta_is(r, "acc_x.node", 11);
    meta_is(r, "acc_x.direction", 1);
    meta_is(r, "acc_y.direction", -2);
    gb_recording_destroy(r);
    /* CR LF line endings */
    r = read_ok(fx("single_crlf.uff"));
    check_channel(r, "acc_x", "m/s^2", 2048.0, 1000, 0, 5e-6);
    gb_recording_destroy(r);
    /* 4E20.12: 13 significant digits */
    r = read_ok(fx("double_ascii.uff"));
    check_channel(r, "force", "N", 10240.0, 5001, 2, 5e-13);
    check_channel(r, "tiny", "V", 10240.0, 5001, 3, 5e-13);
    meta_is(r, "tiny.direction", 6);
    gb_recording_destroy(r);
}

static void independent_writer_binary(void **state)
{
    (void)state;
    gb_recording *le = read_ok(fx("bin_le.uff")), *be = read_ok(fx("bin_be.uff"));
    /* doubles as numpy computed them (its sin may differ from libm's by an ulp) */
    check_channel(le, "force", "N", 10240.0, 5001, 2, 1e-15);
    /* single precision: the float nearest each value */
    check_channel(le, "acc_x", "m/s^2", 2048.0, 1000, 0, 6e-8);
    for (size_t i = 0; i < 2; i++) {
        gb_channel a, b;
        gb_recording_channel(le, i, &a);
        gb_recording_channel(be, i, &b);
        assert_string_equal(a.name, b.name);
        assert_int_equal(a.length, b.length);
        assert_memory_equal(a.data, b.data, a.length * sizeof(double));
    }
    gb_channel c;
    gb_recording_get(le, "acc_x", &c);
    for (size_t i = 0; i < c.length; i++)
        assert_true(c.data[i] == (double)(float)c.data[i]);
    gb_recording_destroy(le);
    gb_recording_destroy(be);
}

/* 151, 164, 2411 skipped; a complex FRF (ASCII and 58b) and an auto spectrum skipped; a
 * time record without ID line 1 named node:direction; a repeated name gets "#2" */
static void mixed_datasets(void **state)
{
    (void)state;
    gb_recording *r = read_ok(fx("mixed.uff"));
    assert_int_equal(gb_recording_count(r), 3);
    gb_channel c;
    const char *names[] = { "7:+Z", "acc_x", "acc_x#2" };
    for (size_t i = 0; i < 3; i++) {
        gb_recording_channel(r, i, &c);
        assert_string_equal(c.name, names[i]);
    }
    check_channel(r, "7:+Z", "m/s^2", 2048.0, 1000, 1, 5e-6);
    check_channel(r, "acc_x", "m/s^2", 2048.0, 1000, 0, 1e-15);
    check_channel(r, "acc_x#2", "m/s^2", 2048.0, 1000, 3, 5e-13);
    meta_is(r, "7:+Z.node", 7);
    meta_is(r, "7:+Z.direction", 3);
    meta_is(r, "acc_x#2.node", 12);
    gb_recording_destroy(r);
    /* selection by the unique name; an absent name is GB_ENOTFOUND */
    const char *want[] = { "acc_x#2" };
    gb_read_options o = { .channels = want, .n_channels = 1 };
    r = gb_recording_read(fx("mixed.uff"), &o);
    assert_non_null(r);
    assert_int_equal(gb_recording_count(r), 1);
    check_channel(r, "acc_x#2", "m/s^2", 2048.0, 1000, 3, 5e-13);
    gb_recording_destroy(r);
    const char *absent[] = { "acc_z" };
    o.channels = absent;
    assert_null(gb_recording_read(fx("mixed.uff"), &o));
    assert_int_equal(gb_error_code(), GB_ENOTFOUND);
    gb_format f;
    assert_int_equal(gb_recording_detect(fx("mixed.uff"), &f), GB_OK);
    assert_int_equal(f, GB_FORMAT_UFF58);
}

static void fortran_notations(void **state)
{
    (void)state;
    static const double want[] = { 1.0, -2.5, 3.25e-3, -4.0e120, 5.0e-101, 0.0, -7.125, 8.0 };
    gb_recording *r = read_ok(fx("fortran.uff"));
    gb_channel c;
    assert_int_equal(gb_recording_get(r, "fortran", &c), GB_OK);
    assert_int_equal(c.length, 8);
    assert_close(c.sample_rate, 2.0, 0, 0);
    for (size_t i = 0; i < 8; i++)
        assert_close(c.data[i], want[i], 0, 1e-15);
    gb_recording_destroy(r);
}

/* Record 7's six-digit increments give whole-hertz rates back exactly, whether the
 * writer rounded or truncated the last digit; other rates keep the digits' precision. */
static void rates_from_six_digits(void **state)
{
    (void)state;
    gb_recording *r = read_ok(fx("rates.uff"));
    static const double want[] = { 65536.0, 51200.0, 44100.0, 1e6 };
    gb_channel c;
    for (size_t i = 0; i < 4; i++) {
        gb_recording_channel(r, i, &c);
        assert_memory_equal(&c.sample_rate, &want[i], sizeof(double));
    }
    gb_recording_channel(r, 6, &c);
    assert_memory_equal(&c.sample_rate, &want[1], sizeof(double));
    gb_recording_channel(r, 4, &c);
    assert_close(c.sample_rate, 1000.0 / 3.0, 0, 2e-6);
    assert_true(c.sample_rate != floor(c.sample_rate));
    gb_recording_channel(r, 5, &c);
    assert_close(c.sample_rate, 0.5, 0, 0);
    gb_recording_destroy(r);
}

static void refused(const char *name, int code, const char *part)
{
    gb_recording *r = gb_recording_read(fx(name), NULL);
    if (r != NULL)
        fail_msg("%s was read", name);
    if (gb_error_code() != code || strstr(gb_error_message(), part) == NULL)
        fail_msg("%s: code %d '%s', expected %d with '%s'", name, gb_error_code(),
                 gb_error_message(), code, part);
}

static void bad_inputs_are_refused(void **state)
{
    (void)state;
    refused("bad_truncated.uff", GB_EDATA, "('acc_x') is truncated: record 12 holds");
    refused("bad_header.uff", GB_EDATA, "is truncated: it ends in record 7 of its 11 header records");
    refused("bad_bytes.uff", GB_EDATA, "its header announces 1000000000 bytes of data, the file has 87");
    refused("bad_binary_short.uff", GB_EDATA, "its header announces 8000 bytes of data");
    refused("bad_nonnumeric.uff", GB_EDATA, "is not a number (record 12, line 16)");
    refused("bad_more_values.uff", GB_EDATA, "more values than the 1000 record 7 announces");
    refused("bad_uneven.uff", GB_EDATA, "abscissa spacing is uneven");
    refused("bad_complex_time.uff", GB_EDATA, "its ordinate is complex (record 7 data type 6)");
    refused("bad_abscissa_hz.uff", GB_EDATA, "abscissa (record 8) is frequency (specific data type 18)");
    refused("bad_no_end.uff", GB_EDATA, "before its closing '    -1' record");
    refused("bad_big_endian_dec.uff", GB_EDATA, "floating-point format 1 is not 2 (IEEE 754)");
    refused("frf_only.uff", GB_EDATA, "its datasets 58 are 2 of type 4 (frequency response function)");
    refused("geometry_only.unv", GB_EDATA, "it has no dataset 58 (datasets found: 151, 164, 2411)");
}

/* Files cut at every length, and every header byte replaced: a clean result or
 * GB_EDATA with a message, never a crash (the fuzzer goes further). */
static void every_prefix_and_byte(void **state)
{
    (void)state;
    const char *srcs[] = { "mixed.uff", "bin_be.uff" };
    for (size_t s = 0; s < 2; s++) {
        FILE *fp = fopen(fx(srcs[s]), "rb");
        assert_non_null(fp);
        static unsigned char buf[1 << 17];
        size_t n = fread(buf, 1, sizeof buf, fp);
        fclose(fp);
        const char *cut = fx("cut.uff");
        for (size_t len = 1; len < n && len < 6000; len += len < 1500 ? 1 : 37) {
            fp = fopen(cut, "wb");
            fwrite(buf, 1, len, fp);
            fclose(fp);
            gb_recording *r = gb_recording_read(cut, NULL);
            if (r == NULL) {
                int code = gb_error_code();
                assert_true(code == GB_EDATA || code == GB_ENOINPUT);
                assert_true(gb_error_message()[0] != '\0');
            }
            gb_recording_destroy(r);
        }
        for (size_t at = 0; at < 1200 && at < n; at += 3) {
            unsigned char keep = buf[at];
            buf[at] = (unsigned char)(at % 2 ? '9' : 'x');
            fp = fopen(cut, "wb");
            fwrite(buf, 1, n, fp);
            fclose(fp);
            buf[at] = keep;
            gb_recording *r = gb_recording_read(cut, NULL);
            if (r == NULL)
                assert_true(gb_error_message()[0] != '\0');
            gb_recording_destroy(r);
        }
    }
}

/* A recording with what a writer must keep: rates (whole and not), units, extremes,
 * NaN/Inf, -0, subnormals, node/direction metadata. */
static gb_recording *awkward_recording(void)
{
    gb_recording *r = gb_recording_create();
    assert_non_null(r);
    const size_t n = 20011;
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 5);
    for (size_t i = 0; i < n; i++)
        x[i] = gb_test_rng_normal(&rng) * pow(10.0, (double)(i % 40) - 20.0);
    x[0] = 1.7976931348623157e308;
    x[1] = -4.9e-324;
    x[2] = -0.0;
    x[3] = 2.2250738585072014e-308;
    x[4] = -1.234e-150;
    x[5] = 9.87e250;
    assert_int_equal(gb_recording_add(r, "acc worm x", "m/s^2", 25600.0, x, n), GB_OK);
    x[6] = NAN;
    x[7] = INFINITY;
    x[8] = -INFINITY;
    assert_int_equal(gb_recording_add(r, "tach_worm", "V", 51200.0, x, n / 2), GB_OK);
    for (size_t i = 0; i < 100; i++)
        x[i] = sin(0.1 * (double)i);
    assert_int_equal(gb_recording_add(r, "slow", "", 1000.0 / 3.0, x, 100), GB_OK);
    free(x);
    assert_int_equal(gb_recording_set_meta_number(r, "acc worm x.node", 17), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(r, "acc worm x.direction", -3), GB_OK);
    return r;
}

static void writer_round_trips(void **state)
{
    (void)state;
    gb_recording *r = awkward_recording();
    for (int binary = 0; binary < 2; binary++) {
        const char *path = fx(binary ? "rt_bin.uff" : "rt_ascii.unv");
        gb_write_options wo = { .format = GB_FORMAT_AUTO, .uff_binary = binary };
        if (gb_recording_write(r, path, &wo) != GB_OK)
            fail_msg("%s", gb_error_message());
        gb_recording *b = read_ok(path);
        assert_int_equal(gb_recording_count(b), 3);
        for (size_t i = 0; i < 3; i++) {
            gb_channel x, y;
            gb_recording_channel(r, i, &x);
            gb_recording_channel(b, i, &y);
            assert_string_equal(x.name, y.name);
            assert_string_equal(x.unit, y.unit);
            assert_int_equal(x.length, y.length);
            /* whole rates exactly (record 7 prints 7 digits of the increment) */
            if (x.sample_rate == floor(x.sample_rate))
                assert_memory_equal(&x.sample_rate, &y.sample_rate, sizeof(double));
            else
                assert_close(y.sample_rate, x.sample_rate, 0, 5e-7);
            if (binary) {
                assert_memory_equal(x.data, y.data, x.length * sizeof(double));
                continue;
            }
            for (size_t k = 0; k < x.length; k++) {
                if (isnan(x.data[k]) || isinf(x.data[k])) {
                    assert_memory_equal(&x.data[k], &y.data[k], sizeof(double));
                } else if (fabs(x.data[k]) < 1e-99 || fabs(x.data[k]) >= 1e100) {
                    assert_close(y.data[k], x.data[k], 1e-320, 5e-12);
                } else {
                    assert_close(y.data[k], x.data[k], 0, 5e-13);
                }
            }
        }
        meta_is(b, "acc worm x.node", 17);
        meta_is(b, "acc worm x.direction", -3);
        meta_is(b, "tach_worm.node", 2);
        gb_recording_destroy(b);
        /* pyuff-style fixed columns: what the independent parse reads */
        char args[1024];
        snprintf(args, sizeof args, "--dump '%s' > '%s'", path, fx("dump.json"));
        run_script(args);
        FILE *fp = fopen(fx("dump.json"), "r");
        assert_non_null(fp);
        char text[8192];
        size_t got = fread(text, 1, sizeof text - 1, fp);
        fclose(fp);
        text[got] = '\0';
        assert_non_null(strstr(text, "\"id1\": \"acc worm x\""));
        assert_non_null(strstr(text, "\"n\": 20011"));
        assert_non_null(strstr(text, "\"rate_raw\": 25600.0"));
    }
    /* the extension picks the writer; .uf too */
    assert_int_equal(gb_recording_format_for_path("x.UFF"), GB_FORMAT_UFF58);
    assert_int_equal(gb_recording_format_for_path("x.unv"), GB_FORMAT_UFF58);
    assert_int_equal(gb_recording_format_for_path("x.uf"), GB_FORMAT_UFF58);
    gb_recording_destroy(r);
}

static void writer_refusals(void **state)
{
    (void)state;
    gb_recording *r = gb_recording_create();
    double x[4] = { 1, 2, 3, 4 };
    char name[100];
    memset(name, 'a', 81);
    name[81] = '\0';
    assert_int_equal(gb_recording_add(r, name, "", 10.0, x, 4), GB_OK);
    gb_write_options wo = { .format = GB_FORMAT_UFF58 };
    assert_int_equal(gb_recording_write(r, fx("long.uff"), &wo), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "does not fit ID line 1"));
    gb_recording_destroy(r);
    r = gb_recording_create();
    assert_int_equal(gb_recording_add(r, "a", "a unit of 21 letters.", 10.0, x, 4), GB_OK);
    assert_int_equal(gb_recording_write(r, fx("unit.uff"), &wo), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "record 9's units label (20 characters)"));
    assert_null(fopen(fx("unit.uff"), "r"));
    gb_recording_destroy(r);
    r = gb_recording_create();
    assert_int_equal(gb_recording_add(r, "a", "V", 10.0, x, 4), GB_OK);
    assert_int_equal(gb_recording_write(r, fx("absent/x.uff"), &wo), GB_ECANTCREAT);
    gb_recording_destroy(r);
    r = gb_recording_create();
    assert_int_equal(gb_recording_write(r, fx("empty.uff"), &wo), GB_EINVAL);
    gb_recording_destroy(r);
}

/* Range reads (the chain's stream): forward windows, jumps back and ahead, across the
 * index steps of an ASCII channel and in binary, equal the channel read whole. */
static void range_reads(void **state)
{
    (void)state;
    gb_recording *r = awkward_recording();
    const char *paths[] = { fx("rr_ascii.uff"), fx("rr_bin.uff") };
    for (int b = 0; b < 2; b++) {
        gb_write_options wo = { .format = GB_FORMAT_UFF58, .uff_binary = b };
        assert_int_equal(gb_recording_write(r, paths[b], &wo), GB_OK);
    }
    for (int b = 0; b < 2; b++) {
        gb_recording *whole = read_ok(paths[b]);
        gb_io_reader *rd = gb_io_open(paths[b], NULL, NULL);
        assert_non_null(rd);
        assert_int_equal(rd->n, 3);
        gb_test_rng rng;
        gb_test_rng_seed(&rng, 99 + (unsigned)b);
        double *out = malloc(20011 * sizeof *out);
        for (int t = 0; t < 400; t++) {
            size_t i = (size_t)(gb_test_rng_uniform(&rng) * 3);
            gb_channel c;
            gb_recording_channel(whole, i, &c);
            size_t o = (size_t)(gb_test_rng_uniform(&rng) * (double)c.length);
            size_t len = 1 + (size_t)(gb_test_rng_uniform(&rng) * (double)(c.length - o - 1));
            if (t % 3 == 0 && len > 700)
                len = 700;
            if (gb_io_read_range(rd, i, o, out, len) != GB_OK)
                fail_msg("%s", gb_error_message());
            assert_memory_equal(out, c.data + o, len * sizeof *out);
            /* and the next window forward */
            if (o + 2 * len <= c.length) {
                assert_int_equal(gb_io_read_range(rd, i, o + len, out, len), GB_OK);
                assert_memory_equal(out, c.data + o + len, len * sizeof *out);
            }
        }
        free(out);
        gb_io_close(rd);
        gb_recording_destroy(whole);
    }
    gb_recording_destroy(r);
}

/* ---- the chain: UFF files against the HDF5 original ---- */

#define CFS 25600.0
static double theta_true(double t)
{
    return 2.0 * M_PI * 20.0 * (t + 0.03 / (2.0 * M_PI * 1.3) * sin(2.0 * M_PI * 1.3 * t));
}

static void chain_on(const char *path, gb_chain_result **out)
{
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    opt.tach_opt.ppr = 25;
    static const char *chans[] = { "acc", "acc_b" };
    opt.channels = chans;
    opt.n_channels = 2;
    opt.samples_per_rev = 256;
    opt.mesh_order = 3;
    *out = gb_chain_run_file(path, NULL, &opt);
    if (*out == NULL)
        fail_msg("%s: %s", path, gb_error_message());
}

/* The peak |x| of acc and acc_b: a rounding of rel of every sample moves an order
 * amplitude by at most 2 rel peak (resampling filter gain and the DFT's sum of |x|/S). */
static const double PEAK[2] = { 1.6, 200.01 };

static void same_indices(const gb_chain_result *a, const gb_chain_result *b, double rel)
{
    assert_int_equal(a->revolutions, b->revolutions);
    assert_int_equal(a->n_channels, b->n_channels);
    assert_close(b->mean_rpm, a->mean_rpm, 0, rel);
    for (size_t i = 0; i < a->n_channels; i++) {
        assert_string_equal(a->channels[i].name, b->channels[i].name);
        if (rel == 0.0)
            assert_memory_equal(&b->channels[i].index, &a->channels[i].index, sizeof(double));
        for (size_t k = 0; k < 8; k++)
            assert_close(b->channels[i].orders[k], a->channels[i].orders[k], 2.0 * rel * PEAK[i], 0);
        printf("      %s: index %.17g vs %.17g (rel %.2g)\n", a->channels[i].name,
               b->channels[i].index, a->channels[i].index,
               fabs(b->channels[i].index / a->channels[i].index - 1.0));
    }
}

static void chain_indices_equal_hdf5(void **state)
{
    (void)state;
    gb_recording *r = gb_recording_create();
    const size_t n = (size_t)(2.0 * CFS);
    gb_test_add_tachs(r, theta_true, n, CFS, 1);
    double *x = malloc(n * sizeof *x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 3);
    for (size_t i = 0; i < n; i++) {
        double th = theta_true((double)i / CFS);
        x[i] = cos(th + 0.5) + 0.3 * cos(3.0 * th) + 0.05 * gb_test_rng_normal(&rng);
    }
    assert_int_equal(gb_recording_add(r, "acc", "m/s^2", CFS, x, n), GB_OK);
    for (size_t i = 0; i < n; i++)
        x[i] = 200.0 + 1e-3 * cos(3.0 * theta_true((double)i / CFS)) + 1e-4 * gb_test_rng_normal(&rng);
    assert_int_equal(gb_recording_add(r, "acc_b", "N", CFS, x, n), GB_OK);
    free(x);
    gb_write_options h5 = { .format = GB_FORMAT_HDF5, .deflate_level = 1 };
    gb_write_options h5f = { .format = GB_FORMAT_HDF5, .deflate_level = 1, .float32 = 1 };
    gb_write_options ua = { .format = GB_FORMAT_UFF58 }, ub = { .format = GB_FORMAT_UFF58, .uff_binary = 1 };
    assert_int_equal(gb_recording_write(r, fx("chain.h5"), &h5), GB_OK);
    assert_int_equal(gb_recording_write(r, fx("chain32.h5"), &h5f), GB_OK);
    assert_int_equal(gb_recording_write(r, fx("chain_ascii.uff"), &ua), GB_OK);
    assert_int_equal(gb_recording_write(r, fx("chain_bin.uff"), &ub), GB_OK);
    gb_recording_destroy(r);
    char args[1024];
    snprintf(args, sizeof args, "'%s' --from-h5 '%s'", tmp, fx("chain.h5"));
    run_script(args);

    gb_chain_result *ref, *ref32, *got;
    chain_on(fx("chain.h5"), &ref);
    chain_on(fx("chain32.h5"), &ref32);
    /* ours, binary: the same doubles, the same bits */
    chain_on(fx("chain_bin.uff"), &got);
    same_indices(ref, got, 0.0);
    gb_chain_result_destroy(got);
    /* ours, ASCII: 13 digits */
    chain_on(fx("chain_ascii.uff"), &got);
    same_indices(ref, got, 5e-13);
    gb_chain_result_destroy(got);
    /* numpy's 58b little-endian doubles: the same bits */
    chain_on(fx("chain_double_le.uff"), &got);
    same_indices(ref, got, 0.0);
    gb_chain_result_destroy(got);
    /* numpy's 58b big-endian singles: the float32 HDF5 file's numbers exactly */
    chain_on(fx("chain_single_be.uff"), &got);
    same_indices(ref32, got, 0.0);
    same_indices(ref, got, 6e-8);
    gb_chain_result_destroy(got);
    /* numpy's ASCII singles (6E13.5): within their six digits */
    chain_on(fx("chain_single_ascii.uff"), &got);
    same_indices(ref, got, 5e-6);
    gb_chain_result_destroy(got);
    /* and the physics: order 3 of acc is 0.3 */
    assert_close(ref->channels[0].index, 0.3, 0, 5e-3);
    gb_chain_result_destroy(ref);
    gb_chain_result_destroy(ref32);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(independent_writer_ascii),
        cmocka_unit_test(independent_writer_binary),
        cmocka_unit_test(mixed_datasets),
        cmocka_unit_test(fortran_notations),
        cmocka_unit_test(rates_from_six_digits),
        cmocka_unit_test(bad_inputs_are_refused),
        cmocka_unit_test(every_prefix_and_byte),
        cmocka_unit_test(writer_round_trips),
        cmocka_unit_test(writer_refusals),
        cmocka_unit_test(range_reads),
        cmocka_unit_test(chain_indices_equal_hdf5),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
