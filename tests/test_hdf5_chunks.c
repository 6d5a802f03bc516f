/* The HDF5 reader's direct chunk path (src/io/recording_hdf5.c): float32 and float64
 * LE chunks that are shuffled and/or deflated, with or without fletcher32 after them,
 * are read with H5Dread_chunk and libdeflate, the checksum verified by
 * src/io/fletcher32.c (tested here against HDF5's loop and what HDF5 stores); every
 * other layout falls back to H5Dread. Property: whatever the layout, the channel equals, bit
 * for bit, what HDF5's own H5Dread converts to double; a corrupt chunk is refused
 * with GB_EDATA naming the channel, never read as garbage. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "../src/io/fletcher32.h"
#include "../src/common/threads.h"

#include <hdf5/serial/hdf5.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

/* 10 chunks, the last one partial: a channel read whole has its chunks inflated on
 * several threads (from 4 chunks on), the same bits as one */
enum { N = 40000, CHUNK = 4096 };

/* float32 values of every kind: smooth, noisy, negative, subnormal, huge, NaN, Inf */
static void make_values(float *v, size_t n)
{
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 7);
    for (size_t i = 0; i < n; i++)
        v[i] = (float)(3.0 * sin(0.01 * (double)i) + 0.1 * gb_test_rng_normal(&rng));
    v[1] = -0.0f;
    v[2] = 1e-42f;   /* subnormal */
    v[3] = 3.0e38f;
    v[4] = NAN;
    v[5] = -INFINITY;
    v[CHUNK] = INFINITY;
    v[n - 1] = -1e-40f;
}

typedef enum {
    LAY_SHUFFLE_DEFLATE,   /* what gb_io_write_hdf5 produces */
    LAY_DEFLATE,
    LAY_SHUFFLE,
    LAY_PLAIN_CHUNKED,
    LAY_FLETCHER,          /* shuffle + deflate + checksum: direct, verified */
    LAY_BIG_ENDIAN,        /* F32BE, shuffle + deflate: falls back */
    LAY_FLOAT64,           /* F64LE, shuffle + deflate */
    LAY_MISSING_CHUNK,     /* the middle chunk never written: the fill value */
    LAY_UNFILTERED_CHUNK,  /* chunk 1 stored with deflate skipped (filter mask) */
    LAY_CORRUPT_CHUNK      /* chunk 1's deflate stream is garbage */
} layout;

static const double FILL = -1.5;

/* A gearbench-recording with one channel "x" of N samples in the given layout. */
static void make_file(const char *path, layout lay, const float *v)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(f >= 0);
    hid_t ts = H5Tcopy(H5T_C_S1), sc = H5Screate(H5S_SCALAR);
    H5Tset_size(ts, H5T_VARIABLE);
    const char *fmt = "gearbench-recording";
    hid_t a = H5Acreate2(f, "format", ts, sc, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, ts, &fmt);
    H5Aclose(a);
    int version = 1;
    a = H5Acreate2(f, "version", H5T_STD_I32LE, sc, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, &version);
    H5Aclose(a);
    hid_t g = H5Gcreate2(f, "channels", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(g >= 0);

    hsize_t n = N, c = CHUNK;
    hid_t space = H5Screate_simple(1, &n, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 1, &c);
    H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &FILL);
    if (lay == LAY_FLETCHER)
        H5Pset_fletcher32(dcpl);
    if (lay != LAY_DEFLATE && lay != LAY_PLAIN_CHUNKED)
        H5Pset_shuffle(dcpl);
    if (lay != LAY_SHUFFLE && lay != LAY_PLAIN_CHUNKED)
        H5Pset_deflate(dcpl, 4);
    hid_t ftype = lay == LAY_BIG_ENDIAN ? H5T_IEEE_F32BE : lay == LAY_FLOAT64 ? H5T_IEEE_F64LE : H5T_IEEE_F32LE;
    hid_t d = H5Dcreate2(g, "x", ftype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    assert_true(d >= 0);
    if (lay == LAY_MISSING_CHUNK) {
        /* chunks 0 and 2 only */
        hsize_t starts[2] = { 0, 2 * CHUNK };
        for (int k = 0; k < 2; k++) {
            hsize_t cnt = k == 0 ? CHUNK : N - 2 * CHUNK;
            hid_t fs = H5Scopy(space), ms = H5Screate_simple(1, &cnt, NULL);
            H5Sselect_hyperslab(fs, H5S_SELECT_SET, &starts[k], NULL, &cnt, NULL);
            assert_true(H5Dwrite(d, H5T_NATIVE_FLOAT, ms, fs, H5P_DEFAULT, v + starts[k]) >= 0);
            H5Sclose(fs);
            H5Sclose(ms);
        }
    } else {
        assert_true(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0);
    }
    if (lay == LAY_UNFILTERED_CHUNK || lay == LAY_CORRUPT_CHUNK) {
        /* replace chunk 1 by hand: shuffled bytes with deflate (filter 1) skipped, or
         * bytes that are no deflate stream at all */
        unsigned char raw[4 * CHUNK];
        const unsigned char *src = (const unsigned char *)(v + CHUNK);
        for (size_t i = 0; i < CHUNK; i++)
            for (int b = 0; b < 4; b++)
                raw[(size_t)b * CHUNK + i] = src[4 * i + (size_t)b];
        size_t bytes = sizeof raw;
        uint32_t mask = 1u << 1;
        if (lay == LAY_CORRUPT_CHUNK) {
            for (size_t i = 0; i < 600; i++)
                raw[i] = (unsigned char)(i * 37u + 11u);
            bytes = 600;
            mask = 0;
        }
        hsize_t off = CHUNK;
        assert_true(H5Dwrite_chunk(d, H5P_DEFAULT, mask, &off, bytes, raw) >= 0);
    }
    double rate = 1000.0;
    a = H5Acreate2(d, "sample_rate", H5T_IEEE_F64LE, sc, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &rate);
    H5Aclose(a);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Gclose(g);
    H5Sclose(sc);
    H5Tclose(ts);
    assert_true(H5Fclose(f) >= 0);
}

/* What HDF5 itself converts the dataset to: the reference, read without our reader. */
static double *hdf5_reference(const char *path)
{
    double *ref = malloc(N * sizeof *ref);
    assert_non_null(ref);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = H5Dopen2(f, "/channels/x", H5P_DEFAULT);
    assert_true(d >= 0);
    assert_true(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, ref) >= 0);
    H5Dclose(d);
    H5Fclose(f);
    return ref;
}

static void check_layout(layout lay, const char *file)
{
    static float v[N];
    make_values(v, N);
    const char *path = gb_test_path(tmp, file);
    make_file(path, lay, v);
    double *ref = hdf5_reference(path);
    gb_recording *rec = gb_recording_read(path, NULL);
    if (rec == NULL)
        fail_msg("%s: %s", file, gb_error_message());
    gb_channel ch;
    assert_int_equal(gb_recording_get(rec, "x", &ch), GB_OK);
    assert_int_equal(ch.length, N);
    for (size_t i = 0; i < N; i++) {
        if (memcmp(&ch.data[i], &ref[i], sizeof(double)) != 0)
            fail_msg("%s: sample %zu is %.9g, HDF5 reads %.9g", file, i, ch.data[i], ref[i]);
    }
    /* and the reference is the data we wrote (the fill value where nothing was) */
    for (size_t i = 0; i < N; i++) {
        int missing = lay == LAY_MISSING_CHUNK && i >= CHUNK && i < 2 * CHUNK;
        double want = missing ? FILL : (double)v[i];
        if (!(isnan(want) ? isnan(ref[i]) : ref[i] == want && signbit(ref[i]) == signbit(want)))
            fail_msg("%s: HDF5 reference sample %zu is %.9g, written %.9g", file, i, ref[i], want);
    }
    free(ref);
    gb_recording_destroy(rec);
}

static void direct_layouts_read_as_hdf5_does(void **state)
{
    (void)state;
    check_layout(LAY_SHUFFLE_DEFLATE, "shuffle_deflate.h5");
    check_layout(LAY_DEFLATE, "deflate.h5");
    check_layout(LAY_SHUFFLE, "shuffle.h5");
    check_layout(LAY_PLAIN_CHUNKED, "plain.h5");
    check_layout(LAY_UNFILTERED_CHUNK, "unfiltered_chunk.h5");
    check_layout(LAY_FLOAT64, "float64.h5");
    check_layout(LAY_FLETCHER, "fletcher.h5");
}

static void other_layouts_fall_back(void **state)
{
    (void)state;
    check_layout(LAY_BIG_ENDIAN, "big_endian.h5");
    check_layout(LAY_MISSING_CHUNK, "missing_chunk.h5");
}

static void corrupt_chunk_is_refused(void **state)
{
    (void)state;
    static float v[N];
    make_values(v, N);
    const char *path = gb_test_path(tmp, "corrupt.h5");
    make_file(path, LAY_CORRUPT_CHUNK, v);
    gb_error_clear();
    gb_recording *rec = gb_recording_read(path, NULL);
    assert_null(rec);
    assert_int_equal(gb_error_code(), GB_EDATA);
    if (strstr(gb_error_message(), "cannot read channel 'x'") == NULL)
        fail_msg("message \"%s\"", gb_error_message());
}

/* The channel read whole on 1, 2 and 3 threads: the same bits in every layout; a
 * chunk that fails its checksum, or two, refused with the same message whatever the
 * threads (the lowest chunk's samples named). */
static gb_recording *read_on(const char *path, int threads)
{
    const int saved = gb_threads_set(threads);
    gb_recording *rec = gb_recording_read(path, NULL);
    gb_threads_set(saved);
    return rec;
}

/* flip one byte in the middle of chunk k (of `chunk` samples) of /channels/x (its
 * checksum then fails) */
static void damage_chunk(const char *path, hsize_t k, hsize_t chunk)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t d = H5Dopen2(f, "/channels/x", H5P_DEFAULT);
    assert_true(d >= 0);
    hsize_t off = k * chunk, stored = 0;
    assert_true(H5Dget_chunk_storage_size(d, &off, &stored) >= 0);
    unsigned char *raw = malloc(stored);
    uint32_t mask = 0;
    assert_true(H5Dread_chunk(d, H5P_DEFAULT, &off, &mask, raw) >= 0);
    raw[stored / 2] ^= 0x10;
    assert_true(H5Dwrite_chunk(d, H5P_DEFAULT, mask, &off, (size_t)stored, raw) >= 0);
    free(raw);
    H5Dclose(d);
    H5Fclose(f);
}

static void threads_give_the_same_bits(void **state)
{
    (void)state;
    static float v[N];
    make_values(v, N);
    const layout lays[] = { LAY_SHUFFLE_DEFLATE, LAY_DEFLATE, LAY_SHUFFLE, LAY_PLAIN_CHUNKED, LAY_FLETCHER,
                            LAY_FLOAT64, LAY_MISSING_CHUNK, LAY_UNFILTERED_CHUNK, LAY_BIG_ENDIAN };
    for (size_t l = 0; l < sizeof lays / sizeof lays[0]; l++) {
        const char *path = gb_test_path(tmp, "threads.h5");
        make_file(path, lays[l], v);
        gb_recording *one = read_on(path, 1);
        if (one == NULL)
            fail_msg("layout %zu: %s", l, gb_error_message());
        gb_channel a;
        assert_int_equal(gb_recording_get(one, "x", &a), GB_OK);
        for (int t = 2; t <= 3; t++) {
            gb_recording *many = read_on(path, t);
            gb_channel b;
            assert_non_null(many);
            assert_int_equal(gb_recording_get(many, "x", &b), GB_OK);
            assert_int_equal(b.length, a.length);
            if (memcmp(a.data, b.data, N * sizeof(double)) != 0)
                fail_msg("layout %zu: %d threads read other bits than one", l, t);
            gb_recording_destroy(many);
        }
        gb_recording_destroy(one);
    }
    /* checksums (the writer's layout: shuffle, deflate, then fletcher32 over the stored
     * bytes; 65536 samples a chunk): chunk 35 of 40 damaged (the second batch of 32
     * chunks the parallel read fetches at a time), then chunk 1 as well */
    enum { LEN = 40 * 65536 - 1000, WCHUNK = 65536 };
    double *x = malloc(LEN * sizeof *x);
    assert_non_null(x);
    for (size_t i = 0; i < LEN; i++)
        x[i] = sin(0.001 * (double)i);
    gb_recording *w = gb_recording_create();
    assert_int_equal(gb_recording_add_owned(w, "x", "V", 1000.0, x, LEN), GB_OK);
    const char *path = gb_test_path(tmp, "damaged.h5");
    gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = 1, .deflate_level = -1 };
    assert_int_equal(gb_recording_write(w, path, &wo), GB_OK);
    gb_recording_destroy(w);
    gb_recording *r1 = read_on(path, 1), *r3 = read_on(path, 3);
    assert_non_null(r1);
    assert_non_null(r3);
    gb_channel c1, c3;
    assert_int_equal(gb_recording_get(r1, "x", &c1), GB_OK);
    assert_int_equal(gb_recording_get(r3, "x", &c3), GB_OK);
    assert_int_equal(c1.length, LEN);
    assert_int_equal(c3.length, LEN);
    assert_memory_equal(c1.data, c3.data, LEN * sizeof(double));
    for (size_t i = 0; i < LEN; i++)
        if (c1.data[i] != (double)(float)sin(0.001 * (double)i))
            fail_msg("sample %zu is %.9g, written %.9g", i, c1.data[i], (double)(float)sin(0.001 * (double)i));
    gb_recording_destroy(r1);
    gb_recording_destroy(r3);
    for (int round = 0; round < 2; round++) {
        damage_chunk(path, round == 0 ? 35 : 1, WCHUNK);
        const char *want = round == 0 ? "samples 2293760-2359295: checksum mismatch"
                                      : "samples 65536-131071: checksum mismatch";
        char first[512] = "";
        for (int t = 1; t <= 3; t++) {
            gb_error_clear();
            gb_recording *rec = read_on(path, t);
            assert_null(rec);
            assert_int_equal(gb_error_code(), GB_EDATA);
            if (strstr(gb_error_message(), want) == NULL)
                fail_msg("%d threads: message \"%s\", not naming %s", t, gb_error_message(), want);
            if (t == 1)
                snprintf(first, sizeof first, "%s", gb_error_message());
            else
                assert_string_equal(gb_error_message(), first);
        }
    }
}

/* Our own writer's files take the direct path; a round trip stays exact across
 * channels of different lengths (the reused buffers) and a one-sample channel, in
 * float32 and float64. */
static void writer_round_trip_across_channels(void **state)
{
    (void)state;
    gb_recording *rec = gb_recording_create();
    const size_t lens[3] = { 200000, 65536, 1 };
    for (int c = 0; c < 3; c++) {
        double *x = malloc(lens[c] * sizeof *x);
        assert_non_null(x);
        for (size_t i = 0; i < lens[c]; i++)
            x[i] = (double)(float)(cos(0.001 * (double)i * (c + 1)) * 100.0 - 3.0 * c);
        char name[8];
        snprintf(name, sizeof name, "c%d", c);
        assert_int_equal(gb_recording_add_owned(rec, name, "V", 512.0, x, lens[c]), GB_OK);
    }
    for (int f32 = 0; f32 <= 1; f32++) {
        const char *path = gb_test_path(tmp, f32 ? "round32.h5" : "round64.h5");
        gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = f32, .deflate_level = -1 };
        assert_int_equal(gb_recording_write(rec, path, &wo), GB_OK);
        gb_recording *back = gb_recording_read(path, NULL);
        assert_non_null(back);
        for (int c = 0; c < 3; c++) {
            gb_channel a, b;
            assert_int_equal(gb_recording_channel(rec, (size_t)c, &a), GB_OK);
            assert_int_equal(gb_recording_get(back, a.name, &b), GB_OK);
            assert_int_equal(b.length, a.length);
            assert_memory_equal(a.data, b.data, a.length * sizeof(double));
        }
        gb_recording_destroy(back);
    }
    gb_recording_destroy(rec);
}

/* ---- Fletcher-32: the fast loop is HDF5's, bit for bit ---- */

static uint64_t rng_state = 0x2545f4914f6cdd1dull;
static unsigned char rnd_byte(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (unsigned char)(rng_state >> 56);
}

/* Against HDF5's own word-by-word loop: every length from 0 to 2000 bytes (odd ones:
 * the trailing byte; 720 = one fold block), long buffers of 0xff (the sums' largest
 * values: both wrap uint32 inside a block) and of zeros, and the reversed form. */
static void fletcher32_equals_hdf5_loop(void **state)
{
    (void)state;
    enum { BIG = 262144 + 3 };
    unsigned char *buf = malloc(BIG);
    assert_non_null(buf);
    for (size_t i = 0; i < BIG; i++)
        buf[i] = rnd_byte();
    for (size_t n = 0; n <= 2000; n++)
        if (gb_fletcher32(buf + n % 7, n) != gb_fletcher32_reference(buf + n % 7, n))
            fail_msg("length %zu: %08x, HDF5 %08x", n, gb_fletcher32(buf, n), gb_fletcher32_reference(buf, n));
    assert_int_equal(gb_fletcher32(buf, BIG), gb_fletcher32_reference(buf, BIG));
    memset(buf, 0xff, BIG);
    for (size_t n = BIG - 3; n <= BIG; n++)
        assert_int_equal(gb_fletcher32(buf, n), gb_fletcher32_reference(buf, n));
    memset(buf, 0, BIG);
    assert_int_equal(gb_fletcher32(buf, BIG), 0u);
    assert_int_equal(gb_fletcher32(NULL, 0), 0u);
    /* "ab": one word 0x6162, sum1 = 0x6162, sum2 = 0x6162 */
    assert_int_equal(gb_fletcher32("ab", 2), 0x61626162u);
    /* "abc": then 0x6300 as the odd byte's word: sum1 = 0xc462, sum2 = 0x6162 + 0xc462 folded */
    assert_int_equal(gb_fletcher32("abc", 3), ((0x6162u + 0xc462u) % 0xffffu) << 16 | 0xc462u);
    assert_int_equal(gb_fletcher32_reversed(0x11223344u), 0x22114433u);
    free(buf);
}

/* Against the checksums HDF5 itself stored: chunks of a uint8 dataset of odd sizes
 * (odd stored lengths: the trailing byte), deflated float32 chunks; each chunk's
 * last 4 bytes, little-endian, are gb_fletcher32 of the rest. */
static void fletcher32_equals_what_hdf5_stores(void **state)
{
    (void)state;
    const char *path = gb_test_path(tmp, "f32sum.h5");
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(f >= 0);
    enum { M = 20011 };
    static unsigned char bytes[M];
    static float v[M];
    for (size_t i = 0; i < M; i++) {
        bytes[i] = rnd_byte();
        v[i] = (float)sin(0.001 * (double)i) + (float)(rnd_byte() % 8) * 1e-3f;
    }
    hsize_t n = M;
    const hsize_t chunks[2] = { 1001, 4096 };
    size_t checked = 0, odd = 0;
    for (int k = 0; k < 2; k++) {
        hid_t space = H5Screate_simple(1, &n, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
        H5Pset_chunk(dcpl, 1, &chunks[k]);
        if (k == 1) {
            H5Pset_shuffle(dcpl);
            H5Pset_deflate(dcpl, 6);
        }
        H5Pset_fletcher32(dcpl);
        hid_t d = H5Dcreate2(f, k == 0 ? "u8" : "f32", k == 0 ? H5T_STD_U8LE : H5T_IEEE_F32LE, space,
                             H5P_DEFAULT, dcpl, H5P_DEFAULT);
        assert_true(d >= 0);
        assert_true(H5Dwrite(d, k == 0 ? H5T_NATIVE_UCHAR : H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                             k == 0 ? (const void *)bytes : (const void *)v) >= 0);
        H5Dflush(d);
        for (hsize_t o = 0; o < n; o += chunks[k]) {
            hsize_t stored = 0;
            assert_true(H5Dget_chunk_storage_size(d, &o, &stored) >= 0);
            assert_true(stored > 4);
            unsigned char *raw = malloc(stored);
            uint32_t mask = 0;
            assert_true(H5Dread_chunk(d, H5P_DEFAULT, &o, &mask, raw) >= 0);
            const size_t m = (size_t)stored - 4;
            const uint32_t have = (uint32_t)raw[m] | (uint32_t)raw[m + 1] << 8 | (uint32_t)raw[m + 2] << 16 |
                                  (uint32_t)raw[m + 3] << 24;
            assert_int_equal(gb_fletcher32(raw, m), have);
            checked++;
            odd += m % 2;
            free(raw);
        }
        H5Dclose(d);
        H5Pclose(dcpl);
        H5Sclose(space);
    }
    H5Fclose(f);
    assert_int_equal(checked, 20 + 5);
    assert_true(odd >= 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(direct_layouts_read_as_hdf5_does),
        cmocka_unit_test(other_layouts_fall_back),
        cmocka_unit_test(corrupt_chunk_is_refused),
        cmocka_unit_test(threads_give_the_same_bits),
        cmocka_unit_test(writer_round_trip_across_channels),
        cmocka_unit_test(fletcher32_equals_hdf5_loop),
        cmocka_unit_test(fletcher32_equals_what_hdf5_stores),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
