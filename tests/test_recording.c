/* Recordings I/O (docs/io.md, include/gearbench/recording.h): round trips through
 * HDF5 (float64, float32), CSV and libsndfile formats with known data; channel
 * selection; detection by content; and every malformed input with its exact code. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "recording_fixtures.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"

/* The library keeps HDF5's include folder private; its headers include each other
 * with quotes, so naming the Debian path is enough. */
#include <hdf5/serial/hdf5.h>
#include <sndfile.h>

#include <dirent.h>
#include <pthread.h>
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>

static char *tmp;

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    return tmp == NULL;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

/* ---- helpers ---- */

static void write_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    fputs(text, fp);
    assert_int_equal(fclose(fp), 0);
}

static void write_bytes(const char *path, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(data, 1, n, fp), n);
    assert_int_equal(fclose(fp), 0);
}

static char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    long size = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *buf = malloc((size_t)size + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)size, fp), (size_t)size);
    buf[size] = '\0';
    fclose(fp);
    *n = (size_t)size;
    return buf;
}

/* Replace every occurrence of `from` by `to` (same length) in a file: attribute
 * names sit in plain text in HDF5 version-1 object headers, which carry no checksum. */
static size_t patch_file(const char *path, const char *from, const char *to)
{
    size_t n, len = strlen(from), hits = 0;
    assert_int_equal(strlen(to), len);
    char *buf = slurp(path, &n);
    for (size_t i = 0; i + len <= n; i++)
        if (memcmp(buf + i, from, len) == 0) {
            memcpy(buf + i, to, len);
            hits++;
        }
    write_bytes(path, buf, n);
    free(buf);
    return hits;
}

static size_t count_files(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

static void expect_read_fails(const char *path, const gb_read_options *opt, int code, const char *needle)
{
    gb_error_clear();
    gb_recording *rec = gb_recording_read(path, opt);
    if (rec != NULL) {
        gb_recording_destroy(rec);
        fail_msg("reading '%s' succeeded; expected code %d", path, code);
    }
    if (gb_error_code() != code || strstr(gb_error_message(), needle) == NULL)
        fail_msg("reading '%s': code %d message \"%s\"; expected code %d with \"%s\"", path,
                 gb_error_code(), gb_error_message(), code, needle);
}

/* A recording with known content: a sine with NaN/Inf/extremes in it at 1 kHz, a
 * pulse channel with ppr at 1 kHz, a short one at 10 Hz, an empty one, and meta. */
static gb_recording *make_reference(size_t n)
{
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    double *a = malloc(n * sizeof *a), *p = malloc(n * sizeof *p);
    assert_non_null(a);
    assert_non_null(p);
    for (size_t i = 0; i < n; i++) {
        a[i] = 3.0 * sin(2.0 * M_PI * 37.0 * (double)i / 1000.0) + 1e-3 * (double)i;
        p[i] = (i / 5) % 2 ? 5.0 : 0.0;
    }
    a[3] = NAN;
    a[4] = INFINITY;
    a[5] = -INFINITY;
    a[6] = DBL_MIN / 4;   /* subnormal */
    a[7] = 1e300;
    a[8] = -0.0;
    assert_int_equal(gb_recording_add_owned(rec, "acc_worm_x", "m/s^2", 1000.0, a, n), GB_OK);
    assert_int_equal(gb_recording_add_owned(rec, "tach_worm", "V", 1000.0, p, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 1, 25), GB_OK);
    double slow[3] = { 1.5, -2.25, 1e-9 };
    assert_int_equal(gb_recording_add(rec, "temperature", "degC", 10.0, slow, 3), GB_OK);
    assert_int_equal(gb_recording_add(rec, "empty", NULL, 1.0, NULL, 0), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "speed_rpm", 1200.0), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "torque_Nm", 4.25), GB_OK);
    assert_int_equal(gb_recording_set_meta_string(rec, "description", "bench run \"3\", 20 degC"), GB_OK);
    assert_int_equal(gb_recording_set_meta_string(rec, "operator", ""), GB_OK);
    return rec;
}

/* Same channels (order, names, units, rates, ppr, lengths) and the same data, each
 * value mapped through `round` (identity or float32), bit for bit. */
static void assert_same(const gb_recording *a, const gb_recording *b, int float32)
{
    assert_int_equal(gb_recording_count(a), gb_recording_count(b));
    for (size_t i = 0; i < gb_recording_count(a); i++) {
        gb_channel x, y;
        assert_int_equal(gb_recording_channel(a, i, &x), GB_OK);
        assert_int_equal(gb_recording_channel(b, i, &y), GB_OK);
        assert_string_equal(x.name, y.name);
        assert_string_equal(x.unit, y.unit);
        assert_true(x.sample_rate == y.sample_rate);
        assert_int_equal(x.ppr, y.ppr);
        assert_int_equal(x.length, y.length);
        for (size_t k = 0; k < x.length; k++) {
            double want = float32 ? (double)(float)x.data[k] : x.data[k];
            if (isnan(want))
                assert_true(isnan(y.data[k]));
            else if (memcmp(&want, &y.data[k], sizeof want) != 0)
                fail_msg("channel '%s' sample %zu: %.17g read back as %.17g", x.name, k, want, y.data[k]);
        }
    }
}

static void assert_same_meta(const gb_recording *a, const gb_recording *b)
{
    assert_int_equal(gb_recording_meta_count(a), gb_recording_meta_count(b));
    for (size_t i = 0; i < gb_recording_meta_count(a); i++) {
        int num_a, num_b;
        const char *ka = gb_recording_meta_key(a, i, &num_a);
        const char *kb = gb_recording_meta_key(b, i, &num_b);
        assert_string_equal(ka, kb);
        assert_int_equal(num_a, num_b);
        if (num_a) {
            double va, vb;
            assert_int_equal(gb_recording_get_meta_number(a, ka, &va), GB_OK);
            assert_int_equal(gb_recording_get_meta_number(b, kb, &vb), GB_OK);
            assert_true(va == vb);
        } else {
            const char *va, *vb;
            assert_int_equal(gb_recording_get_meta_string(a, ka, &va), GB_OK);
            assert_int_equal(gb_recording_get_meta_string(b, kb, &vb), GB_OK);
            assert_string_equal(va, vb);
        }
    }
}

/* ---- the in-memory object ---- */

static void object_channels_and_meta(void **state)
{
    (void)state;
    gb_recording_destroy(NULL);
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    double x[4] = { 1, 2, 3, 4 };
    assert_int_equal(gb_recording_add(rec, "a", "V", 100.0, x, 4), GB_OK);
    assert_int_equal(gb_recording_add(rec, "b", NULL, 50.0, x, 2), GB_OK);
    x[0] = 99;   /* add copied */
    gb_channel c;
    assert_int_equal(gb_recording_get(rec, "a", &c), GB_OK);
    assert_true(c.data[0] == 1.0);
    assert_string_equal(c.unit, "V");
    assert_int_equal(c.length, 4);
    assert_int_equal(gb_recording_get(rec, "b", &c), GB_OK);
    assert_string_equal(c.unit, "");
    assert_int_equal(c.ppr, 0);

    assert_int_equal(gb_recording_add(rec, "a", NULL, 1.0, x, 1), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "duplicate channel 'a'"));
    assert_int_equal(gb_recording_add(rec, "", NULL, 1.0, x, 1), GB_EINVAL);
    assert_int_equal(gb_recording_add(rec, "c", NULL, 0.0, x, 1), GB_EINVAL);
    assert_int_equal(gb_recording_add(rec, "c", NULL, NAN, x, 1), GB_EINVAL);
    assert_int_equal(gb_recording_add(rec, "c", NULL, INFINITY, x, 1), GB_EINVAL);
    assert_int_equal(gb_recording_add(rec, "c", NULL, 1.0, NULL, 3), GB_EINVAL);
    /* add_owned frees the buffer also when it fails (ASan would see a leak). */
    double *owned = malloc(8 * sizeof *owned);
    assert_int_equal(gb_recording_add_owned(rec, "a", NULL, 1.0, owned, 8), GB_EINVAL);
    assert_int_equal(gb_recording_count(rec), 2);

    assert_int_equal(gb_recording_get(rec, "zz", &c), GB_ENOTFOUND);
    assert_string_equal(gb_error_message(), "no channel 'zz' (available: a, b)");
    assert_int_equal(gb_recording_find(rec, "b"), 1);
    assert_int_equal(gb_recording_find(rec, "zz"), -1);
    assert_int_equal(gb_recording_channel(rec, 2, &c), GB_EINVAL);
    assert_int_equal(gb_recording_set_ppr(rec, 0, -1), GB_EINVAL);
    assert_int_equal(gb_recording_set_ppr(rec, 5, 1), GB_EINVAL);
    assert_int_equal(gb_recording_set_ppr(rec, 0, 215), GB_OK);
    assert_int_equal(gb_recording_set_unit(rec, 1, "N"), GB_OK);
    assert_int_equal(gb_recording_set_unit(rec, 1, NULL), GB_OK);
    assert_int_equal(gb_recording_channel(rec, 0, &c), GB_OK);
    assert_int_equal(c.ppr, 215);

    assert_int_equal(gb_recording_remove(rec, 0), GB_OK);
    assert_int_equal(gb_recording_remove(rec, 1), GB_EINVAL);
    assert_int_equal(gb_recording_count(rec), 1);
    assert_int_equal(gb_recording_find(rec, "b"), 0);

    double v;
    const char *s;
    assert_int_equal(gb_recording_set_meta_number(rec, "speed_rpm", 1200), GB_OK);
    assert_int_equal(gb_recording_set_meta_string(rec, "note", "x"), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "note", 2.5), GB_OK);   /* replaces */
    assert_int_equal(gb_recording_meta_count(rec), 2);
    assert_int_equal(gb_recording_get_meta_number(rec, "note", &v), GB_OK);
    assert_true(v == 2.5);
    assert_int_equal(gb_recording_get_meta_string(rec, "note", &s), GB_EINVAL);
    assert_int_equal(gb_recording_get_meta_number(rec, "absent", &v), GB_ENOTFOUND);
    assert_int_equal(gb_recording_get_meta_string(rec, "absent", &s), GB_ENOTFOUND);
    assert_int_equal(gb_recording_set_meta_number(rec, "", 1), GB_EINVAL);
    int is_number = -1;
    assert_string_equal(gb_recording_meta_key(rec, 0, &is_number), "speed_rpm");
    assert_int_equal(is_number, 1);
    assert_null(gb_recording_meta_key(rec, 2, &is_number));
    assert_int_equal(gb_recording_format(rec), GB_FORMAT_AUTO);
    assert_string_equal(gb_format_name(GB_FORMAT_HDF5), "hdf5");
    assert_string_equal(gb_format_name(GB_FORMAT_SNDFILE), "sndfile");
    assert_string_equal(gb_format_name(GB_FORMAT_CSV), "csv");
    gb_recording_destroy(rec);
}

/* ---- HDF5 ---- */

static void hdf5_round_trip_float64(void **state)
{
    (void)state;
    gb_recording *ref = make_reference(200000);
    const char *path = gb_test_path(tmp, "ref64.h5");
    assert_int_equal(gb_recording_write(ref, path, NULL), GB_OK);
    gb_recording *back = gb_recording_read(path, NULL);
    assert_non_null(back);
    assert_int_equal(gb_recording_format(back), GB_FORMAT_HDF5);
    assert_same(ref, back, 0);
    assert_same_meta(ref, back);
    gb_recording_destroy(back);

    /* Compression is on: the pulse train (two levels) shrinks far below 8 bytes a
     * sample; the whole file is well under the raw 3.2 MB. */
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_true(st.st_size < 2400000);
    gb_recording_destroy(ref);
}

static void hdf5_round_trip_float32(void **state)
{
    (void)state;
    gb_recording *ref = make_reference(50000);
    const char *p64 = gb_test_path(tmp, "ref64b.h5"), *p32 = gb_test_path(tmp, "ref32.h5");
    gb_write_options o64 = { .format = GB_FORMAT_HDF5, .float32 = 0, .deflate_level = -1 };
    gb_write_options o32 = { .format = GB_FORMAT_HDF5, .float32 = 1, .deflate_level = -1 };
    assert_int_equal(gb_recording_write(ref, p64, &o64), GB_OK);
    assert_int_equal(gb_recording_write(ref, p32, &o32), GB_OK);
    gb_recording *back = gb_recording_read(p32, NULL);
    assert_non_null(back);
    /* Every value is the nearest float (1e300 overflows to +Inf, as C's cast does). */
    assert_same(ref, back, 1);
    assert_same_meta(ref, back);
    gb_channel c;
    assert_int_equal(gb_recording_get(back, "acc_worm_x", &c), GB_OK);
    assert_true(isinf(c.data[4]) && c.data[4] > 0);
    assert_true(isinf(c.data[5]) && c.data[5] < 0);
    assert_true(isnan(c.data[3]));
    gb_recording_destroy(back);
    struct stat s64, s32;
    assert_int_equal(stat(p64, &s64), 0);
    assert_int_equal(stat(p32, &s32), 0);
    assert_true(s32.st_size < s64.st_size);

    /* Level 0: no filters, still a valid recording. */
    gb_write_options o0 = { .format = GB_FORMAT_HDF5, .deflate_level = 0 };
    const char *p0 = gb_test_path(tmp, "ref0.h5");
    assert_int_equal(gb_recording_write(ref, p0, &o0), GB_OK);
    back = gb_recording_read(p0, NULL);
    assert_non_null(back);
    assert_same(ref, back, 0);
    gb_recording_destroy(back);
    gb_write_options bad = { .format = GB_FORMAT_HDF5, .deflate_level = 10 };
    assert_int_equal(gb_recording_write(ref, p0, &bad), GB_EINVAL);
    gb_recording_destroy(ref);
}

/* An HDF5 file made with the raw API, as other tools (h5py, MATLAB) make them:
 * fixed-length strings (null- and space-padded), variable-length strings, a float32
 * dataset, an int16 dataset, an integer sample_rate, no creation order. */
static void write_string_attr(hid_t obj, const char *name, const char *value, int variable, H5T_str_t pad)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    if (variable) {
        H5Tset_size(type, H5T_VARIABLE);
    } else {
        H5Tset_size(type, strlen(value) + (pad == H5T_STR_SPACEPAD ? 3 : 0) + (pad == H5T_STR_NULLTERM));
        H5Tset_strpad(type, pad);
    }
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(attr >= 0);
    if (variable) {
        assert_true(H5Awrite(attr, type, &value) >= 0);
    } else {
        char buf[256];
        memset(buf, pad == H5T_STR_SPACEPAD ? ' ' : 0, sizeof buf);
        memcpy(buf, value, strlen(value));
        assert_true(H5Awrite(attr, type, buf) >= 0);
    }
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
}

typedef enum { RAW_OK, RAW_NO_FORMAT, RAW_WRONG_FORMAT, RAW_VERSION2, RAW_NO_CHANNELS, RAW_NO_RATE,
               RAW_ZERO_RATE, RAW_2D, RAW_STRINGS, RAW_SOFT_LINK, RAW_USERBLOCK, RAW_BAD_PPR,
               RAW_UNWRITTEN } raw_kind;

static void make_raw_h5(const char *path, raw_kind kind)
{
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    if (kind == RAW_USERBLOCK)
        H5Pset_userblock(fcpl, 512);
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
    H5Pclose(fcpl);
    assert_true(f >= 0);
    if (kind != RAW_NO_FORMAT)
        write_string_attr(f, "format", kind == RAW_WRONG_FORMAT ? "something-else" : "gearbench-recording",
                          0, H5T_STR_NULLTERM);
    int version = kind == RAW_VERSION2 ? 2 : 1;
    gb_test_h5_number_attr(f, "version", H5T_STD_I64LE, H5T_NATIVE_INT, &version);
    if (kind != RAW_NO_CHANNELS) {
        hid_t g = H5Gcreate2(f, "channels", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        /* "b_f32": float32 [0.5, 1.5, ...]; "a_i16": int16 counts; read back by name. */
        hsize_t n = 10;
        hid_t space = H5Screate_simple(1, &n, NULL);
        float f32[10];
        short i16[10];
        for (int i = 0; i < 10; i++) {
            f32[i] = 0.5f + (float)i;
            i16[i] = (short)(-1000 * i);
        }
        hid_t d = H5Dcreate2(g, "b_f32", H5T_IEEE_F32BE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, f32);
        if (kind != RAW_NO_RATE) {
            double rate = kind == RAW_ZERO_RATE ? 0.0 : 25600.0;
            gb_test_h5_number_attr(d, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &rate);
        }
        write_string_attr(d, "unit", "m/s^2", 0, H5T_STR_SPACEPAD);
        H5Dclose(d);
        d = H5Dcreate2(g, "a_i16", H5T_STD_I16LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        H5Dwrite(d, H5T_NATIVE_SHORT, H5S_ALL, H5S_ALL, H5P_DEFAULT, i16);
        long long irate = 1000;
        gb_test_h5_number_attr(d, "sample_rate", H5T_STD_I64LE, H5T_NATIVE_LLONG, &irate);
        write_string_attr(d, "unit", "counts", 1, H5T_STR_NULLTERM);
        int ppr = kind == RAW_BAD_PPR ? -3 : 1024;
        gb_test_h5_number_attr(d, "ppr", H5T_STD_I64LE, H5T_NATIVE_INT, &ppr);
        H5Dclose(d);
        H5Sclose(space);
        if (kind == RAW_2D) {
            hsize_t dims[2] = { 3, 4 };
            double zeros[12] = { 0 };
            hid_t s2 = H5Screate_simple(2, dims, NULL);
            d = H5Dcreate2(g, "c_2d", H5T_IEEE_F64LE, s2, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
            H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros);
            double rate = 1.0;
            gb_test_h5_number_attr(d, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &rate);
            H5Dclose(d);
            H5Sclose(s2);
        }
        if (kind == RAW_STRINGS) {
            hsize_t ns = 2;
            hid_t s1 = H5Screate_simple(1, &ns, NULL), st = H5Tcopy(H5T_C_S1);
            H5Tset_size(st, 4);
            d = H5Dcreate2(g, "c_text", st, s1, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
            H5Dwrite(d, st, H5S_ALL, H5S_ALL, H5P_DEFAULT, "abcdefgh");
            double rate = 1.0;
            gb_test_h5_number_attr(d, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &rate);
            H5Dclose(d);
            H5Tclose(st);
            H5Sclose(s1);
        }
        if (kind == RAW_UNWRITTEN) {
            /* A billion samples announced, none stored: 8 GB for a file of a few kB. */
            hsize_t big = 1000000000, chunk = 4096;
            hid_t sb = H5Screate_simple(1, &big, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
            H5Pset_chunk(dcpl, 1, &chunk);
            d = H5Dcreate2(g, "c_huge", H5T_IEEE_F64LE, sb, H5P_DEFAULT, dcpl, H5P_DEFAULT);
            double rate = 1.0;
            gb_test_h5_number_attr(d, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &rate);
            H5Dclose(d);
            H5Pclose(dcpl);
            H5Sclose(sb);
        }
        if (kind == RAW_SOFT_LINK)
            H5Lcreate_soft("/channels/a_i16", g, "c_link", H5P_DEFAULT, H5P_DEFAULT);
        H5Gclose(g);
    }
    hid_t m = H5Gcreate2(f, "meta", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    write_string_attr(m, "description", "made with the raw API", 1, H5T_STR_NULLTERM);
    double speed = 1800;
    gb_test_h5_number_attr(m, "speed_rpm", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, &speed);
    int gear = 215;
    gb_test_h5_number_attr(m, "gear_teeth", H5T_STD_U8LE, H5T_NATIVE_INT, &gear);
    H5Gclose(m);
    assert_true(H5Fclose(f) >= 0);
}

static void hdf5_foreign_writers(void **state)
{
    (void)state;
    for (int ub = 0; ub < 2; ub++) {
        const char *path = gb_test_path(tmp, ub ? "raw_ub.h5" : "raw.h5");
        make_raw_h5(path, ub ? RAW_USERBLOCK : RAW_OK);
        gb_format fmt;
        assert_int_equal(gb_recording_detect(path, &fmt), GB_OK);
        assert_int_equal(fmt, GB_FORMAT_HDF5);
        gb_recording *rec = gb_recording_read(path, NULL);
        if (rec == NULL)
            fail_msg("%s", gb_error_message());
        assert_int_equal(gb_recording_count(rec), 2);
        gb_channel c;
        /* No creation order tracked: channels come by name. */
        assert_int_equal(gb_recording_channel(rec, 0, &c), GB_OK);
        assert_string_equal(c.name, "a_i16");
        assert_string_equal(c.unit, "counts");
        assert_true(c.sample_rate == 1000.0);
        assert_int_equal(c.ppr, 1024);
        for (int i = 0; i < 10; i++)
            assert_true(c.data[i] == -1000.0 * i);
        assert_int_equal(gb_recording_channel(rec, 1, &c), GB_OK);
        assert_string_equal(c.name, "b_f32");
        assert_string_equal(c.unit, "m/s^2");   /* space padding removed */
        assert_true(c.sample_rate == 25600.0);
        assert_int_equal(c.ppr, 0);
        for (int i = 0; i < 10; i++)
            assert_true(c.data[i] == 0.5 + i);
        const char *s;
        double v;
        assert_int_equal(gb_recording_get_meta_string(rec, "description", &s), GB_OK);
        assert_string_equal(s, "made with the raw API");
        assert_int_equal(gb_recording_get_meta_number(rec, "speed_rpm", &v), GB_OK);
        assert_true(v == 1800.0);
        assert_int_equal(gb_recording_get_meta_number(rec, "gear_teeth", &v), GB_OK);
        assert_true(v == 215.0);
        gb_recording_destroy(rec);
    }
}

static void hdf5_malformed(void **state)
{
    (void)state;
    static const struct { raw_kind kind; int code; const char *needle; } cases[] = {
        { RAW_NO_FORMAT, GB_EDATA, "not a gearbench-recording" },
        { RAW_WRONG_FORMAT, GB_EDATA, "not a gearbench-recording (format 'something-else')" },
        { RAW_VERSION2, GB_EDATA, "version 2 is not supported" },
        { RAW_NO_CHANNELS, GB_EDATA, "without a /channels group" },
        { RAW_NO_RATE, GB_EDATA, "channel 'b_f32' has no sample_rate attribute" },
        { RAW_ZERO_RATE, GB_EDATA, "channel 'b_f32' has sample_rate 0" },
        { RAW_2D, GB_EDATA, "channel 'c_2d' is not a 1-D dataset (rank 2)" },
        { RAW_STRINGS, GB_EDATA, "channel 'c_text' is not numeric" },
        { RAW_SOFT_LINK, GB_EDATA, "/channels/c_link is a link" },
        { RAW_BAD_PPR, GB_EDATA, "has ppr -3" },
        { RAW_UNWRITTEN, GB_EDATA, "channel 'c_huge' has 1000000000 samples but no stored data" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "bad%zu.h5", i);
        const char *path = gb_test_path(tmp, name);
        make_raw_h5(path, cases[i].kind);
        expect_read_fails(path, NULL, cases[i].code, cases[i].needle);
        /* The message names the file. */
        assert_non_null(strstr(gb_error_message(), path));
    }
}

static void hdf5_truncated_and_patched(void **state)
{
    (void)state;
    gb_recording *ref = make_reference(30000);
    const char *path = gb_test_path(tmp, "full.h5");
    assert_int_equal(gb_recording_write(ref, path, NULL), GB_OK);
    gb_recording_destroy(ref);
    size_t n;
    char *buf = slurp(path, &n);
    /* Cut in the middle of the data, and just after the superblock. */
    const char *cut = gb_test_path(tmp, "cut.h5");
    write_bytes(cut, buf, n / 2);
    expect_read_fails(cut, NULL, GB_EDATA, "cut.h5");
    write_bytes(cut, buf, 100);
    expect_read_fails(cut, NULL, GB_EDATA, "as HDF5 (truncated or corrupt)");
    /* Only the signature. */
    write_bytes(cut, buf, 8);
    expect_read_fails(cut, NULL, GB_EDATA, "as HDF5");
    free(buf);

    /* Our own file with its attributes renamed by patching the bytes: the object
     * headers are checksummed (HDF5 1.10 format), so the patch is refused as corruption,
     * not read as a file without the attribute (RAW_NO_RATE tests that one). */
    const char *p2 = gb_test_path(tmp, "patched.h5");
    ref = make_reference(1000);
    assert_int_equal(gb_recording_write(ref, p2, NULL), GB_OK);
    gb_recording_destroy(ref);
    assert_int_equal(patch_file(p2, "sample_rate", "sample_rat_"), 4);
    expect_read_fails(p2, NULL, GB_EDATA, "checksum mismatch in its metadata: the file is corrupt");
    assert_int_equal(patch_file(p2, "sample_rat_", "sample_rate"), 4);
    gb_recording *back = gb_recording_read(p2, NULL);
    assert_non_null(back);
    gb_recording_destroy(back);
    assert_int_equal(patch_file(p2, "format", "formax"), 1);
    expect_read_fails(p2, NULL, GB_EDATA, "cannot read attribute 'format': checksum mismatch in its metadata");
}

/* ---- CSV ---- */

static gb_recording *make_uniform(size_t n, double rate)
{
    gb_recording *rec = gb_recording_create();
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
    for (size_t i = 0; i < n; i++) {
        a[i] = cos(0.01 * (double)i) * 1e-3;
        b[i] = (double)i * 0.1 - 7.0;
    }
    a[1] = NAN;
    b[2] = -INFINITY;
    assert_int_equal(gb_recording_add_owned(rec, "acc_gear_y", "m/s^2", rate, a, n), GB_OK);
    assert_int_equal(gb_recording_add_owned(rec, "tach_gear", "", rate, b, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 1, 215), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "speed_rpm", 1200), GB_OK);
    assert_int_equal(gb_recording_set_meta_string(rec, "code", "1200"), GB_OK);   /* stays a string */
    assert_int_equal(gb_recording_set_meta_string(rec, "note", "say \"hi\"\nback\\slash"), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "gap", NAN), GB_OK);
    return rec;
}

/* A CSV read in ranges (the open scans it once and keeps where each block of rows starts):
 * three blocks of 64 Ki rows and a part, comment and blank lines among the rows, channels
 * read side by side at uneven offsets and a selection that skips a column, against the
 * exact values written with %.17g; and a wide file (blocks of a few rows). */
static void csv_ranges(void **state)
{
    (void)state;
    const char *path = gb_test_path(tmp, "long.csv");
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    const size_t N = 3 * 65536 + 1234;
    fprintf(fp, "# sample_rate_hz = 1000\n# unit b = V\n# ppr c = 7\ntime_s,a,b,c\n");
    for (size_t k = 0; k < N; k++) {
        if (k % 50000 == 7)
            fprintf(fp, "# a comment among the rows\n\n");
        fprintf(fp, "%.17g,%.17g,%.17g,%.17g\n", (double)k / 1000.0, sin(0.001 * (double)k),
                (double)k * 1e-7 - 3.0, cos(0.37 * (double)k) * 1e5);
    }
    fclose(fp);
    gb_recording_file *f = gb_recording_file_open(path, NULL);
    if (f == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_recording_file_count(f), 3);
    gb_channel c;
    assert_int_equal(gb_recording_file_channel(f, 1, &c), GB_OK);
    assert_string_equal(c.unit, "V");
    assert_int_equal(c.length, N);
    assert_true(c.sample_rate == 1000.0);
    assert_int_equal(gb_recording_file_channel(f, 2, &c), GB_OK);
    assert_int_equal(c.ppr, 7);
    double *out = malloc(70000 * sizeof *out);
    assert_non_null(out);
    const size_t starts[] = { 0, 65530, 131071, 65536, 3, N - 70000, 190000 };
    for (size_t s = 0; s < sizeof starts / sizeof starts[0]; s++)
        for (size_t ch = 0; ch < 3; ch++) {
            size_t o = starts[s], len = o + 70000 <= N ? 70000 : N - o;
            assert_int_equal(gb_recording_file_read(f, ch, o, out, len), GB_OK);
            for (size_t j = 0; j < len; j++) {
                double k = (double)(o + j);
                double want = ch == 0 ? sin(0.001 * k) : ch == 1 ? k * 1e-7 - 3.0 : cos(0.37 * k) * 1e5;
                if (out[j] != want)
                    fail_msg("channel %zu sample %zu: %.17g, expected %.17g", ch, o + j, out[j], want);
            }
        }
    gb_recording_file_close(f);
    /* a selection: only c */
    gb_read_options ro = { 0 };
    const char *only[] = { "c" };
    ro.channels = only;
    ro.n_channels = 1;
    gb_recording *rec = gb_recording_read(path, &ro);
    if (rec == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_recording_count(rec), 1);
    assert_int_equal(gb_recording_get(rec, "c", &c), GB_OK);
    assert_int_equal(c.ppr, 7);
    for (size_t j = 0; j < N; j += 997)
        assert_true(c.data[j] == cos(0.37 * (double)j) * 1e5);
    gb_recording_destroy(rec);
    /* wide: 3000 channels, so blocks of BLOCK_DOUBLES / 3000 = 1398 rows */
    path = gb_test_path(tmp, "wide.csv");
    fp = fopen(path, "w");
    assert_non_null(fp);
    fprintf(fp, "time_s");
    for (int i = 0; i < 3000; i++)
        fprintf(fp, ",c%d", i);
    fputc('\n', fp);
    for (int k = 0; k < 3000; k++) {
        fprintf(fp, "%.17g", k / 100.0);
        for (int i = 0; i < 3000; i++)
            fprintf(fp, ",%d", k * 3 + i);
        fputc('\n', fp);
    }
    fclose(fp);
    f = gb_recording_file_open(path, NULL);
    if (f == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_recording_file_channel(f, 2999, &c), GB_OK);
    assert_true(fabs(c.sample_rate - 100.0) < 1e-9);
    assert_int_equal(gb_recording_file_read(f, 2999, 1390, out, 20), GB_OK);
    for (int j = 0; j < 20; j++)
        assert_true(out[j] == (double)((1390 + j) * 3 + 2999));
    assert_int_equal(gb_recording_file_read(f, 5, 0, out, 3000), GB_OK);
    for (int j = 0; j < 3000; j++)
        assert_true(out[j] == (double)(j * 3 + 5));
    gb_recording_file_close(f);
    free(out);
}

static void csv_round_trip(void **state)
{
    (void)state;
    gb_recording *ref = make_uniform(5000, 25600.0);
    const char *path = gb_test_path(tmp, "rec.csv");
    assert_int_equal(gb_recording_write(ref, path, NULL), GB_OK);
    gb_recording *back = gb_recording_read(path, NULL);
    if (back == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_recording_format(back), GB_FORMAT_CSV);
    assert_same(ref, back, 0);
    /* NaN meta compares unequal to itself: check it apart, the rest exactly. */
    double v;
    assert_int_equal(gb_recording_get_meta_number(back, "gap", &v), GB_OK);
    assert_true(isnan(v));
    assert_int_equal(gb_recording_set_meta_number(back, "gap", 0.0), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(ref, "gap", 0.0), GB_OK);
    assert_same_meta(ref, back);
    gb_recording_destroy(back);

    /* Writing CSV needs one rate and one length. */
    assert_int_equal(gb_recording_add(ref, "slow", NULL, 10.0, (double[]){ 1, 2 }, 2), GB_OK);
    assert_int_equal(gb_recording_write(ref, gb_test_path(tmp, "mixed.csv"), NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "one rate and length"));
    gb_recording_destroy(ref);
    ref = gb_recording_create();
    assert_int_equal(gb_recording_add(ref, "a,b", NULL, 10.0, (double[]){ 1, 2 }, 2), GB_OK);
    assert_int_equal(gb_recording_write(ref, gb_test_path(tmp, "comma.csv"), NULL), GB_EINVAL);
    gb_recording_destroy(ref);
    ref = gb_recording_create();
    assert_int_equal(gb_recording_write(ref, gb_test_path(tmp, "none.csv"), NULL), GB_EINVAL);
    gb_recording_destroy(ref);
}

static void csv_hand_written(void **state)
{
    (void)state;
    /* A spreadsheet export: BOM, CRLF, blanks, comments, times with 6 significant
     * digits starting at 10 s (rate 3 kHz: 1/3000 s = 0.000333333...). */
    const char *path = gb_test_path(tmp, "hand.csv");
    FILE *fp = fopen(path, "wb");
    fputs("\xEF\xBB\xBF# exported by a DAQ\r\n# meta site = rig 2\r\n time_s , \"a\" ,b\r\n", fp);
    for (int i = 0; i < 3000; i++)
        fprintf(fp, "%.6f, %g ,%s\r\n", 10.0 + i / 3000.0, 0.25 * i, i == 7 ? "nan" : i == 8 ? "-inf" : "1e-3");
    fputs("\r\n\r\n", fp);
    fclose(fp);
    gb_recording *rec = gb_recording_read(path, NULL);
    if (rec == NULL)
        fail_msg("%s", gb_error_message());
    gb_channel c;
    assert_int_equal(gb_recording_get(rec, "a", &c), GB_OK);
    assert_int_equal(c.length, 3000);
    /* (n - 1) / (t_last - t_first) from times printed to 1e-6 s: within 2e-6/1 s. */
    assert_close(c.sample_rate, 3000.0, 0.0, 3e-6);
    assert_true(c.data[2999] == 0.25 * 2999);
    assert_int_equal(gb_recording_get(rec, "b", &c), GB_OK);
    assert_true(isnan(c.data[7]));
    assert_true(isinf(c.data[8]) && c.data[8] < 0);
    assert_true(c.data[9] == 1e-3);
    const char *s;
    assert_int_equal(gb_recording_get_meta_string(rec, "site", &s), GB_OK);
    assert_string_equal(s, "rig 2");
    gb_recording_destroy(rec);
}

static void csv_malformed(void **state)
{
    (void)state;
    static const struct { const char *text; int code; const char *needle; } cases[] = {
        { "time_s,a,b\n0,1,2\n0.1,1\n0.2,1,2\n", GB_EDATA, "line 3: 2 values, expected 3" },
        { "time_s,a,b\n0,1,2\n0.1,1,2,3\n", GB_EDATA, "line 3: 4 values, expected 3" },
        { "# c\ntime_s,a\n0,1\n0.1,x1\n", GB_EDATA, "line 4: 'x1' in column 'a' is not a number" },
        { "time_s,a\n0,1\n0.1,1.5.2\n", GB_EDATA, "line 3: '1.5.2'" },
        { "time_s,a\n0,1\n0.1,\n", GB_EDATA, "line 3: empty value in column 'a'" },
        { "time_s,a\n0,1\n0.3,2\n0.6,3\n0.4,4\n", GB_EDATA, "time_s is not uniform: data row 2 (line 3) is at 0.29999999999999999 s" },
        /* 10 % of a sample interval off the grid: more than rounding of printed times. */
        { "time_s,a\n0,1\n0.1,2\n0.21,3\n0.3,4\n0.4,5\n", GB_EDATA, "data row 3 (line 4) is at 0.20999999999999999 s" },
        { "time_s,a\n0,1\n# pause\n0.3,2\n0.6,3\n0.4,4\n", GB_EDATA, "data row 2 is at 0.29999999999999999 s" },
        { "time_s,a\n0,1\n0,2\n", GB_EDATA, "time_s does not increase" },
        { "time_s,a\n0,1\n", GB_EDATA, "needs two rows" },
        { "time_s,a\n", GB_EDATA, "0 data rows" },
        { "time_s,a\nnan,1\n0.1,2\n", GB_EDATA, "line 2: time_s is not finite" },
        { "time_s,a,a\n0,1,2\n0.1,1,2\n", GB_EDATA, "duplicate column 'a'" },
        { "time_s,a,,b\n0,1,2,3\n", GB_EDATA, "column 3 has no name" },
        { "time_s\n0\n0.1\n", GB_EDATA, "no channel columns" },
        { "# unit zz = V\ntime_s,a\n0,1\n0.1,2\n", GB_EDATA, "line 1: unit for 'zz', which is not a column" },
        { "# ppr a = 2.5\ntime_s,a\n0,1\n0.1,2\n", GB_EDATA, "ppr '2.5' is not an integer" },
        { "# sample_rate_hz = -3\ntime_s,a\n0,1\n", GB_EDATA, "sample_rate_hz '-3'" },
        { "# sample_rate_hz = 10\ntime_s,a\n0,1\n0.2,2\n", GB_EDATA, "expected 0.10000000000000001" },
        { "# meta note = \"open\ntime_s,a\n0,1\n0.1,2\n", GB_EDATA, "line 1: unterminated" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "bad%zu.csv", i);
        const char *path = gb_test_path(tmp, name);
        write_text(path, cases[i].text);
        expect_read_fails(path, NULL, cases[i].code, cases[i].needle);
        assert_non_null(strstr(gb_error_message(), path));
    }
    /* A header not starting with time_s is not recognised as CSV at all... */
    const char *path = gb_test_path(tmp, "notime.csv");
    write_text(path, "t,a\n0,1\n1,2\n");
    expect_read_fails(path, NULL, GB_ENOINPUT, "not a recording");
    /* ...and says why when CSV is asked for. */
    gb_read_options opt = { .format = GB_FORMAT_CSV };
    expect_read_fails(path, &opt, GB_EDATA, "the first column is 't', not 'time_s'");
    /* A zero byte in a text line. */
    write_bytes(path, "time_s,a\n0,1\0\n", 14);
    expect_read_fails(path, NULL, GB_EDATA, "line 2: not text");
}

/* ---- libsndfile formats ---- */

/* Two 16-bit channels with known integer samples: libsndfile hands back v / 32768. */
static void write_audio(const char *path, int format, int frames)
{
    SF_INFO info = { .samplerate = 25600, .channels = 3, .format = format };
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    if (sf == NULL)
        fail_msg("libsndfile cannot write '%s': %s", path, sf_strerror(NULL));
    short *buf = malloc((size_t)frames * 3 * sizeof *buf);
    for (int i = 0; i < frames; i++) {
        buf[3 * i] = (short)((i * 37) % 65536 - 32768);
        buf[3 * i + 1] = (short)(i % 2 ? 16384 : -16384);
        buf[3 * i + 2] = (short)(i % 1000);
    }
    assert_int_equal(sf_writef_short(sf, buf, frames), frames);
    free(buf);
    assert_int_equal(sf_close(sf), 0);
}

static double audio_value(int ch, int i)
{
    int v = ch == 0 ? (i * 37) % 65536 - 32768 : ch == 1 ? (i % 2 ? 16384 : -16384) : i % 1000;
    return v / 32768.0;
}

static void sndfile_formats(void **state)
{
    (void)state;
    static const struct { const char *name; int format; } formats[] = {
        { "run.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_16 },
        { "run.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16 },
        { "run.rf64", SF_FORMAT_RF64 | SF_FORMAT_PCM_16 },
        { "run.w64", SF_FORMAT_W64 | SF_FORMAT_PCM_16 },
        /* libsndfile stores the shorts in float and double files unnormalised, and
         * they are read back as stored (floats read as floats) */
        { "runf.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT },
        { "rund.w64", SF_FORMAT_W64 | SF_FORMAT_DOUBLE },
    };
    /* More frames than one read block (16384 samples / 3 channels). */
    const int frames = 70001;
    for (size_t f = 0; f < sizeof formats / sizeof formats[0]; f++) {
        const char *path = gb_test_path(tmp, formats[f].name);
        write_audio(path, formats[f].format, frames);
        gb_format fmt;
        assert_int_equal(gb_recording_detect(path, &fmt), GB_OK);
        assert_int_equal(fmt, GB_FORMAT_SNDFILE);

        /* No sidecar: ch0, ch1, ch2 with the values as libsndfile normalises them. */
        const int subtype = formats[f].format & SF_FORMAT_SUBMASK;
        const double unit = subtype == SF_FORMAT_FLOAT || subtype == SF_FORMAT_DOUBLE ? 32768.0 : 1.0;
        gb_recording *rec = gb_recording_read(path, NULL);
        if (rec == NULL)
            fail_msg("%s: %s", path, gb_error_message());
        assert_int_equal(gb_recording_format(rec), GB_FORMAT_SNDFILE);
        assert_int_equal(gb_recording_count(rec), 3);
        for (int ch = 0; ch < 3; ch++) {
            gb_channel c;
            assert_int_equal(gb_recording_channel(rec, (size_t)ch, &c), GB_OK);
            char want[8];
            snprintf(want, sizeof want, "ch%d", ch);
            assert_string_equal(c.name, want);
            assert_true(c.sample_rate == 25600.0);
            assert_int_equal(c.length, frames);
            for (int i = 0; i < frames; i++)
                if (c.data[i] != unit * audio_value(ch, i))
                    fail_msg("%s ch%d[%d] = %.17g, expected %.17g", path, ch, i, c.data[i],
                             unit * audio_value(ch, i));
        }
        gb_recording_destroy(rec);

        /* The sidecar names the channels, gives units, scales and a ppr. */
        char sidecar[4200];
        snprintf(sidecar, sizeof sidecar, "%s.channels", path);
        write_text(sidecar, "# name unit scale [ppr]\n"
                            "acc_worm_x  m/s^2  9.81   # full scale = 1 g\n"
                            "\n"
                            "tach_worm   V      10  25\n"
                            "temp        -      -0.5\n");
        rec = gb_recording_read(path, NULL);
        if (rec == NULL)
            fail_msg("%s: %s", path, gb_error_message());
        gb_channel c;
        assert_int_equal(gb_recording_get(rec, "acc_worm_x", &c), GB_OK);
        assert_string_equal(c.unit, "m/s^2");
        assert_int_equal(c.ppr, 0);
        for (int i = 0; i < frames; i += 97)
            assert_true(c.data[i] == unit * audio_value(0, i) * 9.81);
        assert_int_equal(gb_recording_get(rec, "tach_worm", &c), GB_OK);
        assert_string_equal(c.unit, "V");
        assert_int_equal(c.ppr, 25);
        assert_true(c.data[1] == unit * 5.0 && c.data[2] == unit * -5.0);
        assert_int_equal(gb_recording_get(rec, "temp", &c), GB_OK);
        assert_string_equal(c.unit, "");
        assert_true(c.data[999] == unit * (-0.5 * 999 / 32768.0));
        gb_recording_destroy(rec);

        /* --names wins over the sidecar (units empty, scale 1). */
        gb_read_options opt = { .names = "x, y ,z" };
        rec = gb_recording_read(path, &opt);
        assert_non_null(rec);
        assert_int_equal(gb_recording_get(rec, "y", &c), GB_OK);
        assert_true(c.data[1] == unit * 0.5);
        assert_string_equal(c.unit, "");
        gb_recording_destroy(rec);

        /* A subset: only tach_worm is stored. */
        const char *want[] = { "tach_worm" };
        gb_read_options sub = { .channels = want, .n_channels = 1 };
        rec = gb_recording_read(path, &sub);
        assert_non_null(rec);
        assert_int_equal(gb_recording_count(rec), 1);
        assert_int_equal(gb_recording_get(rec, "tach_worm", &c), GB_OK);
        assert_int_equal(c.length, frames);
        gb_recording_destroy(rec);
        remove(sidecar);
    }

    /* The other sidecar name: run.channels beside run.wav. */
    const char *wav = gb_test_path(tmp, "run.wav");
    write_text(gb_test_path(tmp, "run.channels"), "a\nb\nc V\n");
    gb_recording *rec = gb_recording_read(wav, NULL);
    assert_non_null(rec);
    gb_channel c;
    assert_int_equal(gb_recording_get(rec, "c", &c), GB_OK);
    assert_string_equal(c.unit, "V");
    gb_recording_destroy(rec);
    remove(gb_test_path(tmp, "run.channels"));
}

/* A float WAV keeps its values as stored (no normalisation, beyond +-1, NaN kept),
 * times the sidecar's scale. */
static void float_wav_keeps_values(void **state)
{
    (void)state;
    const char *wav = gb_test_path(tmp, "float.wav");
    SF_INFO info = { .samplerate = 1000, .channels = 2, .format = SF_FORMAT_WAV | SF_FORMAT_FLOAT };
    SNDFILE *sf = sf_open(wav, SFM_WRITE, &info);
    assert_non_null(sf);
    enum { FRAMES = 20000 };
    float *buf = malloc(2 * FRAMES * sizeof *buf);
    assert_non_null(buf);
    for (int i = 0; i < FRAMES; i++) {
        buf[2 * i] = (float)(1e3 * sin(0.01 * i));
        buf[2 * i + 1] = i == 777 ? NAN : (float)(i - 5000) * 0.25f;
    }
    assert_int_equal(sf_writef_float(sf, buf, FRAMES), FRAMES);
    assert_int_equal(sf_close(sf), 0);
    char sidecar[4200];
    snprintf(sidecar, sizeof sidecar, "%s.channels", wav);
    write_text(sidecar, "big V 1\nramp m/s2 2 0\n");
    gb_recording *rec = gb_recording_read(wav, NULL);
    if (rec == NULL)
        fail_msg("%s", gb_error_message());
    gb_channel a, b;
    assert_int_equal(gb_recording_get(rec, "big", &a), GB_OK);
    assert_int_equal(gb_recording_get(rec, "ramp", &b), GB_OK);
    assert_int_equal(a.length, FRAMES);
    for (int i = 0; i < FRAMES; i++) {
        if (a.data[i] != (double)buf[2 * i])
            fail_msg("big[%d] = %.17g, stored %.9g", i, a.data[i], (double)buf[2 * i]);
        if (i == 777)
            assert_true(isnan(b.data[i]));
        else if (b.data[i] != 2.0 * (double)buf[2 * i + 1])
            fail_msg("ramp[%d] = %.17g, stored %.9g x 2", i, b.data[i], (double)buf[2 * i + 1]);
    }
    gb_recording_destroy(rec);
    free(buf);
    remove(sidecar);
}

static void sndfile_malformed(void **state)
{
    (void)state;
    const char *wav = gb_test_path(tmp, "bad.wav");
    char sidecar[4200];
    snprintf(sidecar, sizeof sidecar, "%s.channels", wav);
    write_audio(wav, SF_FORMAT_WAV | SF_FORMAT_FLOAT, 100);

    write_text(sidecar, "a\nb\n");
    expect_read_fails(wav, NULL, GB_EDATA, "describes 2 channels but");
    assert_non_null(strstr(gb_error_message(), "bad.wav.channels"));
    write_text(sidecar, "a\nb\nc\nd\n");
    expect_read_fails(wav, NULL, GB_EDATA, "describes 4 channels but");
    write_text(sidecar, "a V 1\nb V zero\nc\n");
    expect_read_fails(wav, NULL, GB_EDATA, "line 2: scale 'zero'");
    write_text(sidecar, "a V 0\nb\nc\n");
    expect_read_fails(wav, NULL, GB_EDATA, "line 1: scale '0'");
    write_text(sidecar, "a V 1 1 1\nb\nc\n");
    expect_read_fails(wav, NULL, GB_EDATA, "line 1: more than 4 fields");
    write_text(sidecar, "a V 1 -2\nb\nc\n");
    expect_read_fails(wav, NULL, GB_EDATA, "line 1: ppr '-2'");
    write_text(sidecar, "a\nb\na\n");
    expect_read_fails(wav, NULL, GB_EDATA, "channel name 'a' appears twice");
    write_text(sidecar, "\"\" V\nb\nc\n");
    expect_read_fails(wav, NULL, GB_EDATA, "line 1: an empty channel name");
    write_text(sidecar, "a \"N m\nb\nc\n");
    expect_read_fails(wav, NULL, GB_EDATA, "line 1: a quote");
    write_text(sidecar, "\"acc x\" \"m/s^2\" 2\nb\nc\n");   /* quoted words: names with spaces */
    gb_recording *q = gb_recording_read(wav, NULL);
    assert_non_null(q);
    gb_channel qa;
    assert_int_equal(gb_recording_get(q, "acc x", &qa), GB_OK);
    assert_string_equal(qa.unit, "m/s^2");
    gb_recording_destroy(q);
    remove(sidecar);
    /* a sidecar that is not text or not a file: bounded, never a hang */
    char *longline = malloc(6000);
    memset(longline, 'x', 5999);
    longline[5999] = '\0';
    write_text(sidecar, longline);
    free(longline);
    expect_read_fails(wav, NULL, GB_EDATA, "longer than 4096 bytes");
    remove(sidecar);
    assert_int_equal(mkfifo(sidecar, 0600), 0);
    expect_read_fails(wav, NULL, GB_EDATA, "is not a regular file");
    remove(sidecar);

    gb_read_options opt = { .names = "a,b" };
    expect_read_fails(wav, &opt, GB_EINVAL, "2 channel names given for");
    opt.names = "a,b,c,d";
    expect_read_fails(wav, &opt, GB_EINVAL, "4 channel names given for");
    opt.names = "a,,c";
    expect_read_fails(wav, &opt, GB_EINVAL, "empty channel name");
    opt.names = "a,b,a";
    expect_read_fails(wav, &opt, GB_EINVAL, "'a' given twice");

    /* Names only make sense for audio. */
    gb_recording *ref = make_uniform(10, 100.0);
    const char *h5 = gb_test_path(tmp, "names.h5");
    assert_int_equal(gb_recording_write(ref, h5, NULL), GB_OK);
    gb_recording_destroy(ref);
    opt.names = "a,b";
    expect_read_fails(h5, &opt, GB_EINVAL, "only be given for audio files");

    /* A WAV, W64 or RF64 whose header announces more than the file holds was cut
     * short: refused, never read as a shorter recording (libsndfile would). Cut to
     * 6 bytes short, to half, and to 64 bytes (hardly more than the header). */
    const int cut_formats[] = { SF_FORMAT_WAV | SF_FORMAT_FLOAT, SF_FORMAT_WAV | SF_FORMAT_PCM_16,
                                SF_FORMAT_W64 | SF_FORMAT_PCM_16, SF_FORMAT_RF64 | SF_FORMAT_PCM_16 };
    size_t n;
    char *buf;
    for (size_t k = 0; k < sizeof cut_formats / sizeof *cut_formats; k++) {
        const char *cut = gb_test_path(tmp, "cut.audio");
        write_audio(cut, cut_formats[k], 1000);
        buf = slurp(cut, &n);
        const size_t keep[] = { n - 6, n / 2 };
        for (size_t j = 0; j < 2; j++) {
            write_bytes(cut, buf, keep[j]);
            expect_read_fails(cut, NULL, GB_EDATA, "is truncated: its header announces");
        }
        /* 64 bytes: truncated, or (a float WAV's, a W64's or an RF64's header being
         * longer) no format at all; refused either way */
        write_bytes(cut, buf, 64);
        assert_null(gb_recording_read(cut, NULL));
        assert_true(gb_error_code() == GB_EDATA || gb_error_code() == GB_ENOINPUT);
        /* whole, it reads */
        write_bytes(cut, buf, n);
        gb_recording *whole = gb_recording_read(cut, NULL);
        assert_non_null(whole);
        gb_recording_destroy(whole);
        free(buf);
    }
    /* A RIFF size 8 bytes too large (the whole file's size: a common writer's slip)
     * with its data complete is read. */
    write_audio(wav, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 100);
    buf = slurp(wav, &n);
    const uint32_t riff = (uint32_t)n;
    memcpy(buf + 4, &riff, 4);
    write_bytes(wav, buf, n);
    free(buf);
    gb_recording *rec = gb_recording_read(wav, NULL);
    assert_non_null(rec);
    gb_channel c;
    assert_int_equal(gb_recording_channel(rec, 0, &c), GB_OK);
    assert_int_equal(c.length, 100);
    gb_recording_destroy(rec);
    /* A FLAC cut in the middle: its STREAMINFO gives the true length. */
    const char *flac = gb_test_path(tmp, "cut.flac");
    write_audio(flac, SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 50000);
    buf = slurp(flac, &n);
    write_bytes(flac, buf, n / 2);
    free(buf);
    expect_read_fails(flac, NULL, GB_EDATA, "is truncated");
}

/* Audio written and read back: double WAV/W64/RF64 bit for bit (NaN and Inf kept),
 * float WAV to float rounding, FLAC to 24-bit quantisation of each channel's peak;
 * names, units and ppr through the sidecar; what audio cannot hold is refused. */
static void sndfile_write_round_trip(void **state)
{
    (void)state;
    gb_recording *ref = make_uniform(5000, 25600.0);
    const char *names[] = { "r.wav", "r.w64", "r.rf64" };
    for (size_t k = 0; k < 3; k++) {
        const char *p = gb_test_path(tmp, names[k]);
        assert_int_equal(gb_recording_write(ref, p, NULL), GB_OK);
        gb_recording *back = gb_recording_read(p, NULL);
        assert_non_null(back);
        assert_int_equal(gb_recording_format(back), GB_FORMAT_SNDFILE);
        assert_same(ref, back, 0);
        gb_recording_destroy(back);
    }
    const char *wav = gb_test_path(tmp, "f.wav");
    gb_write_options f32 = { .float32 = 1 };
    assert_int_equal(gb_recording_write(ref, wav, &f32), GB_OK);
    gb_recording *back = gb_recording_read(wav, NULL);
    assert_non_null(back);
    assert_same(ref, back, 1);
    gb_recording_destroy(back);

    /* FLAC: finite values only */
    const char *flac = gb_test_path(tmp, "r.flac");
    assert_int_equal(gb_recording_write(ref, flac, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "NaN/Inf"));
    gb_recording *fin = gb_recording_create();
    double x[3000], y[3000];
    for (int i = 0; i < 3000; i++) {
        x[i] = 0.37 * sin(0.01 * i) + 2.0;
        y[i] = -1e-4 * cos(0.003 * i);
    }
    assert_int_equal(gb_recording_add(fin, "tach", "V", 1000.0, x, 3000), GB_OK);
    assert_int_equal(gb_recording_add(fin, "acc", "m/s^2", 1000.0, y, 3000), GB_OK);
    assert_int_equal(gb_recording_set_ppr(fin, 0, 1), GB_OK);
    assert_int_equal(gb_recording_write(fin, flac, NULL), GB_OK);
    back = gb_recording_read(flac, NULL);
    assert_non_null(back);
    gb_channel a, b;
    assert_int_equal(gb_recording_get(back, "tach", &a), GB_OK);
    assert_int_equal(gb_recording_get(back, "acc", &b), GB_OK);
    assert_string_equal(b.unit, "m/s^2");
    assert_int_equal(a.ppr, 1);
    assert_int_equal(a.length, 3000);
    /* 24-bit PCM of the peak: half a step of 2^-23 of the peak, plus the scale's rounding */
    for (int i = 0; i < 3000; i++) {
        assert_true(fabs(a.data[i] - x[i]) <= 2.37 * 0.5 / 8388608.0 * 1.0001);
        assert_true(fabs(b.data[i] - y[i]) <= 1e-4 * 0.5 / 8388608.0 * 1.0001);
    }
    gb_recording_destroy(back);

    /* one rate and length, a whole number of Hz, names a sidecar can hold */
    assert_int_equal(gb_recording_add(fin, "slow", "", 500.0, x, 10), GB_OK);
    assert_int_equal(gb_recording_write(fin, wav, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "one rate and length"));
    gb_recording_destroy(fin);
    fin = gb_recording_create();
    assert_int_equal(gb_recording_add(fin, "a", "", 1000.5, x, 10), GB_OK);
    assert_int_equal(gb_recording_write(fin, wav, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "not a whole number of Hz"));
    gb_recording_destroy(fin);
    fin = gb_recording_create();
    /* a name or unit with spaces is quoted in the sidecar and comes back as written */
    assert_int_equal(gb_recording_add(fin, "torque worm", "N m", 1000.0, x, 10), GB_OK);
    assert_int_equal(gb_recording_write(fin, wav, NULL), GB_OK);
    back = gb_recording_read(wav, NULL);
    assert_non_null(back);
    assert_int_equal(gb_recording_get(back, "torque worm", &a), GB_OK);
    assert_string_equal(a.unit, "N m");
    assert_int_equal(a.length, 10);
    gb_recording_destroy(back);
    gb_recording_destroy(fin);
    /* a '#' or a quote cannot be held */
    fin = gb_recording_create();
    assert_int_equal(gb_recording_add(fin, "a#b", "", 1000.0, x, 10), GB_OK);
    assert_int_equal(gb_recording_write(fin, wav, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "without '#'"));
    gb_recording_destroy(fin);
    fin = gb_recording_create();
    assert_int_equal(gb_recording_add(fin, "a", "\"V\"", 1000.0, x, 10), GB_OK);
    assert_int_equal(gb_recording_write(fin, wav, NULL), GB_EINVAL);
    gb_recording_destroy(fin);
    gb_recording_destroy(ref);
}

/* Bit flips in the global heap of a recording as our writer made it before the
 * checksummed format (HDF5 1.8-style metadata, the root `format` and every `unit` a
 * variable-length string in the global heap: the files users already have) crashed
 * HDF5 1.10.8 itself or made it loop for ever (50 of 200 such flips segfaulted, 2
 * hung). The metadata walk runs in a child process first: every flip now reads or is
 * refused with GB_EDATA, and the process lives on. */
static void write_old_style(const char *path)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(f >= 0);
    write_string_attr(f, "format", "gearbench-recording", 1, H5T_STR_NULLTERM);
    int version = 1;
    gb_test_h5_number_attr(f, "version", H5T_STD_I32LE, H5T_NATIVE_INT, &version);
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    hid_t g = H5Gcreate2(f, "channels", H5P_DEFAULT, gcpl, H5P_DEFAULT);
    H5Pclose(gcpl);
    enum { LEN = 20000 };
    static float x[LEN];
    for (size_t i = 0; i < LEN; i++)
        x[i] = (float)sin(0.01 * (double)i);
    hsize_t n = LEN, chunk = 8192;
    hid_t space = H5Screate_simple(1, &n, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 1, &chunk);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 4);
    static const char *const names[3] = { "tach_worm", "acc_worm_x", "acc_worm_y" };
    for (int c = 0; c < 3; c++) {
        hid_t d = H5Dcreate2(g, names[c], H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        assert_true(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, x) >= 0);
        double rate = 25600.0;
        gb_test_h5_number_attr(d, "sample_rate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &rate);
        write_string_attr(d, "unit", c == 0 ? "V" : "m/s^2", 1, H5T_STR_NULLTERM);
        H5Dclose(d);
    }
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Gclose(g);
    H5Fclose(f);
}

static void hdf5_bit_flips_never_crash(void **state)
{
    (void)state;
    const char *src = gb_test_path(tmp, "old_style.h5");
    write_old_style(src);
    gb_recording *good = gb_recording_read(src, NULL);
    assert_non_null(good);
    gb_channel gc;
    assert_int_equal(gb_recording_get(good, "acc_worm_x", &gc), GB_OK);
    assert_string_equal(gc.unit, "m/s^2");
    gb_recording_destroy(good);
    size_t n;
    char *orig = slurp(src, &n);
    assert_non_null(orig);
    size_t heap = 0;
    for (size_t i = 0; i + 4 <= n && heap == 0; i++)
        if (memcmp(orig + i, "GCOL", 4) == 0)
            heap = i;
    assert_true(heap > 0);
    const char *flip = gb_test_path(tmp, "flip.h5");
    size_t read_ok = 0, refused = 0;
    for (size_t off = 0; off < 240 && heap + off < n; off += 2) {
        orig[heap + off] ^= (char)(1u << (off % 8));
        write_bytes(flip, orig, n);
        orig[heap + off] ^= (char)(1u << (off % 8));
        gb_recording *rec = gb_recording_read(flip, NULL);
        if (rec != NULL) {
            read_ok++;
            gb_recording_destroy(rec);
        } else {
            refused++;
            if (gb_error_code() != GB_EDATA)
                fail_msg("flip at heap + %zu: code %d (%s)", off, gb_error_code(), gb_error_message());
        }
    }
    assert_int_equal(read_ok + refused, 120);
    assert_true(refused > 0);
    free(orig);
}

/* ---- selection, detection, generic failures ---- */

static void channel_subsets(void **state)
{
    (void)state;
    gb_recording *ref = make_reference(1000);
    const char *h5 = gb_test_path(tmp, "sub.h5");
    assert_int_equal(gb_recording_write(ref, h5, NULL), GB_OK);
    gb_recording_destroy(ref);
    ref = make_uniform(100, 50.0);
    const char *csv = gb_test_path(tmp, "sub.csv");
    assert_int_equal(gb_recording_write(ref, csv, NULL), GB_OK);
    gb_recording_destroy(ref);

    const char *want[] = { "temperature", "tach_worm" };
    gb_read_options opt = { .channels = want, .n_channels = 2 };
    gb_recording *rec = gb_recording_read(h5, &opt);
    assert_non_null(rec);
    assert_int_equal(gb_recording_count(rec), 2);
    gb_channel c;
    /* File order is kept. */
    assert_int_equal(gb_recording_channel(rec, 0, &c), GB_OK);
    assert_string_equal(c.name, "tach_worm");
    assert_int_equal(c.ppr, 25);
    assert_int_equal(gb_recording_channel(rec, 1, &c), GB_OK);
    assert_string_equal(c.name, "temperature");
    assert_true(c.data[1] == -2.25);
    assert_int_equal(gb_recording_meta_count(rec), 4);
    gb_recording_destroy(rec);

    const char *want_csv[] = { "tach_gear" };
    gb_read_options opt_csv = { .channels = want_csv, .n_channels = 1 };
    rec = gb_recording_read(csv, &opt_csv);
    assert_non_null(rec);
    assert_int_equal(gb_recording_count(rec), 1);
    assert_int_equal(gb_recording_get(rec, "tach_gear", &c), GB_OK);
    assert_int_equal(c.ppr, 215);
    assert_int_equal(c.length, 100);
    assert_true(c.data[99] == 99 * 0.1 - 7.0);
    gb_recording_destroy(rec);

    const char *absent[] = { "tach_worm", "acc_gear_z" };
    gb_read_options bad = { .channels = absent, .n_channels = 2 };
    expect_read_fails(h5, &bad, GB_ENOTFOUND, "no channel 'acc_gear_z' in");
    assert_non_null(strstr(gb_error_message(), "available: acc_worm_x, tach_worm, temperature, empty"));
    expect_read_fails(csv, &bad, GB_ENOTFOUND, "no channel 'tach_worm'");
    const char *twice[] = { "tach_worm", "tach_worm" };
    gb_read_options dup = { .channels = twice, .n_channels = 2 };
    expect_read_fails(h5, &dup, GB_EINVAL, "selected twice");
}

static void detection_by_content(void **state)
{
    (void)state;
    gb_recording *ref = make_uniform(20, 100.0);
    /* An HDF5 file called .csv, a CSV file called .h5, a WAV called .dat. */
    const char *h5_as_csv = gb_test_path(tmp, "really_h5.csv");
    gb_write_options h5opt = { .format = GB_FORMAT_HDF5, .deflate_level = -1 };
    assert_int_equal(gb_recording_write(ref, h5_as_csv, &h5opt), GB_OK);
    const char *csv_as_h5 = gb_test_path(tmp, "really_csv.h5");
    gb_write_options csvopt = { .format = GB_FORMAT_CSV };
    assert_int_equal(gb_recording_write(ref, csv_as_h5, &csvopt), GB_OK);
    const char *wav_as_dat = gb_test_path(tmp, "really_wav.dat");
    write_audio(wav_as_dat, SF_FORMAT_WAV | SF_FORMAT_PCM_24, 10);
    gb_format f;
    assert_int_equal(gb_recording_detect(h5_as_csv, &f), GB_OK);
    assert_int_equal(f, GB_FORMAT_HDF5);
    assert_int_equal(gb_recording_detect(csv_as_h5, &f), GB_OK);
    assert_int_equal(f, GB_FORMAT_CSV);
    assert_int_equal(gb_recording_detect(wav_as_dat, &f), GB_OK);
    assert_int_equal(f, GB_FORMAT_SNDFILE);
    gb_recording *a = gb_recording_read(h5_as_csv, NULL), *b = gb_recording_read(csv_as_h5, NULL);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(gb_recording_format(a), GB_FORMAT_HDF5);
    assert_int_equal(gb_recording_format(b), GB_FORMAT_CSV);
    assert_same(ref, a, 0);
    assert_same(ref, b, 0);
    gb_recording_destroy(a);
    gb_recording_destroy(b);
    gb_recording_destroy(ref);
    /* Forcing the wrong reader fails cleanly. */
    gb_read_options as_csv = { .format = GB_FORMAT_CSV };
    expect_read_fails(h5_as_csv, &as_csv, GB_EDATA, "");
    gb_read_options as_h5 = { .format = GB_FORMAT_HDF5 };
    expect_read_fails(csv_as_h5, &as_h5, GB_EDATA, "as HDF5");
    gb_read_options as_audio = { .format = GB_FORMAT_SNDFILE };
    expect_read_fails(csv_as_h5, &as_audio, GB_ENOINPUT, "as audio");
}

static void unreadable_inputs(void **state)
{
    (void)state;
    gb_format f;
    const char *missing = gb_test_path(tmp, "missing.h5");
    expect_read_fails(missing, NULL, GB_ENOINPUT, "cannot open '");
    assert_non_null(strstr(gb_error_message(), "No such file or directory"));
    assert_int_equal(gb_recording_detect(missing, &f), GB_ENOINPUT);
    expect_read_fails(tmp, NULL, GB_ENOINPUT, "it is a folder");
    expect_read_fails("", NULL, GB_ENOINPUT, "empty input path");
    const char *empty = gb_test_path(tmp, "empty.h5");
    write_text(empty, "");
    expect_read_fails(empty, NULL, GB_ENOINPUT, "the file is empty");
    /* A PNG, random bytes, plain text. */
    static const unsigned char png[] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13,
                                         'I', 'H', 'D', 'R', 0, 0, 0, 1, 0, 0, 0, 1, 8, 6, 0, 0, 0 };
    const char *p = gb_test_path(tmp, "image.png");
    write_bytes(p, png, sizeof png);
    expect_read_fails(p, NULL, GB_ENOINPUT, "not a recording");
    assert_int_equal(gb_recording_detect(p, &f), GB_ENOINPUT);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 42);
    unsigned char noise[4096];
    for (size_t i = 0; i < sizeof noise; i++)
        noise[i] = (unsigned char)(gb_test_rng_uniform(&rng) * 256);
    const char *r = gb_test_path(tmp, "noise.bin");
    write_bytes(r, noise, sizeof noise);
    expect_read_fails(r, NULL, GB_ENOINPUT, "not a recording");
    const char *t = gb_test_path(tmp, "notes.txt");
    write_text(t, "hello\nworld\n");
    expect_read_fails(t, NULL, GB_ENOINPUT, "not a recording");
}

/* ---- writing safely ---- */

static void failed_writes_leave_nothing(void **state)
{
    (void)state;
    gb_recording *ref = make_reference(100000);
    assert_int_equal(gb_recording_write(ref, gb_test_path(tmp, "no/such/dir/x.h5"), NULL), GB_ECANTCREAT);
    assert_non_null(strstr(gb_error_message(), "no/such/dir/x.h5"));

    char *dir = gb_test_tmpdir();
    const char *target = gb_test_path(dir, "keep.h5");
    const char *target_csv = gb_test_path(dir, "keep.csv");
    write_text(target, "precious");
    write_text(target_csv, "precious too");
    size_t before = count_files(dir);

    /* Refused before anything is written. */
    gb_recording *bad = gb_recording_create();
    assert_int_equal(gb_recording_add(bad, "a/b", NULL, 1.0, (double[]){ 1 }, 1), GB_OK);
    assert_int_equal(gb_recording_write(bad, target, NULL), GB_EINVAL);
    gb_recording_destroy(bad);
    assert_int_equal(gb_recording_add(ref, "x", NULL, 3.0, (double[]){ 1 }, 1), GB_OK);
    assert_int_equal(gb_recording_write(ref, target_csv, NULL), GB_EINVAL);

    /* Failing part way: the file-size limit stops the writes (EFBIG). */
    struct rlimit old, lim;
    getrlimit(RLIMIT_FSIZE, &old);
    lim = old;
    lim.rlim_cur = 64 * 1024;
    signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    int rc_h5 = gb_recording_write(ref, target, NULL);
    char msg_h5[1024];
    snprintf(msg_h5, sizeof msg_h5, "%s", gb_error_message());
    gb_recording *uni = make_uniform(20000, 10.0);
    int rc_csv = gb_recording_write(uni, target_csv, NULL);
    gb_recording_destroy(uni);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, SIG_DFL);
    if (rc_h5 != GB_EIO)
        fail_msg("HDF5 write under a 64 KiB limit: %d (%s)", rc_h5, msg_h5);
    assert_non_null(strstr(msg_h5, "keep.h5"));
    assert_int_equal(rc_csv, GB_EIO);

    size_t n;
    char *content = slurp(target, &n);
    assert_string_equal(content, "precious");
    free(content);
    content = slurp(target_csv, &n);
    assert_string_equal(content, "precious too");
    free(content);
    assert_int_equal(count_files(dir), before);   /* no temporary left behind */

    /* And a good write replaces the file. */
    assert_int_equal(gb_recording_write(ref, target, NULL), GB_OK);
    gb_recording *back = gb_recording_read(target, NULL);
    assert_non_null(back);
    assert_same(ref, back, 0);
    gb_recording_destroy(back);
    assert_int_equal(count_files(dir), before);
    gb_test_rmtree(dir);
    free(dir);
    gb_recording_destroy(ref);
}

/* Several threads reading and writing HDF5 at once (as OpenMP callers do): the
 * library serialises HDF5 internally, so every thread gets its own data back. */
typedef struct worker {
    int id;
    int failures;
} worker;

static void *worker_run(void *arg)
{
    worker *w = arg;
    for (int round = 0; round < 6; round++) {
        gb_recording *rec = gb_recording_create();
        double x[2000];
        for (int i = 0; i < 2000; i++)
            x[i] = w->id * 1e6 + round * 1e3 + i;
        char name[64];
        snprintf(name, sizeof name, "thread%d_round%d.h5", w->id, round);
        char *path = malloc(strlen(tmp) + sizeof name + 2);
        sprintf(path, "%s/%s", tmp, name);
        if (gb_recording_add(rec, "x", "V", 1000.0 + w->id, x, 2000) != GB_OK ||
            gb_recording_write(rec, path, NULL) != GB_OK)
            w->failures++;
        gb_recording *back = gb_recording_read(path, NULL);
        gb_channel c;
        if (back == NULL || gb_recording_get(back, "x", &c) != GB_OK || c.length != 2000 ||
            c.sample_rate != 1000.0 + w->id || memcmp(c.data, x, sizeof x) != 0)
            w->failures++;
        gb_recording_destroy(back);
        gb_recording_destroy(rec);
        free(path);
    }
    return NULL;
}

static void concurrent_reads_and_writes(void **state)
{
    (void)state;
    enum { N = 4 };
    pthread_t th[N];
    worker w[N];
    for (int i = 0; i < N; i++) {
        w[i] = (worker){ i, 0 };
        assert_int_equal(pthread_create(&th[i], NULL, worker_run, &w[i]), 0);
    }
    for (int i = 0; i < N; i++) {
        assert_int_equal(pthread_join(th[i], NULL), 0);
        assert_int_equal(w[i].failures, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(object_channels_and_meta),
        cmocka_unit_test(hdf5_round_trip_float64),
        cmocka_unit_test(hdf5_round_trip_float32),
        cmocka_unit_test(hdf5_foreign_writers),
        cmocka_unit_test(hdf5_malformed),
        cmocka_unit_test(hdf5_truncated_and_patched),
        cmocka_unit_test(csv_round_trip),
        cmocka_unit_test(csv_ranges),
        cmocka_unit_test(csv_hand_written),
        cmocka_unit_test(csv_malformed),
        cmocka_unit_test(sndfile_formats),
        cmocka_unit_test(float_wav_keeps_values),
        cmocka_unit_test(sndfile_malformed),
        cmocka_unit_test(sndfile_write_round_trip),
        cmocka_unit_test(hdf5_bit_flips_never_crash),
        cmocka_unit_test(channel_subsets),
        cmocka_unit_test(detection_by_content),
        cmocka_unit_test(unreadable_inputs),
        cmocka_unit_test(failed_writes_leave_nothing),
        cmocka_unit_test(concurrent_reads_and_writes),
    };
    return cmocka_run_group_tests_name("recording", tests, setup, teardown);
}
