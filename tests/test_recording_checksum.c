/* FLAC read in ranges, and the checksums of the CSV and audio files gearbench writes
 * (docs/io.md "Memory", "Checksums and corruption"):
 * - a FLAC file read by range (gb_io_open's driver, never whole) gives the samples of
 *   the whole read (gb_io_read_sndfile), bit for bit, at uneven offsets, side by side,
 *   backwards; and the known integers libsndfile normalises;
 * - every single-bit flip of a CSV, a WAV + sidecar and a FLAC + sidecar written by
 *   gb_recording_write is refused with GB_EDATA (or, where allowed, reads the same samples);
 * - a CSV and a WAV from other tools (no trailer, no checksum line) read as before. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "../src/io/driver.h"
#include "../src/io/recording_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sndfile.h>
#include <sys/stat.h>

static char *tmp;

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    return tmp == NULL;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    unsigned char *buf = malloc((size_t)len + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)len, fp), (size_t)len);
    fclose(fp);
    *n = (size_t)len;
    return buf;
}

static void spit(const char *path, const unsigned char *buf, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(buf, 1, n, fp), n);
    fclose(fp);
}

/* three 16-bit channels of known integers: libsndfile hands back v / 32768 */
static short sample16(int ch, long i)
{
    return (short)(ch == 0 ? (i * 37) % 65536 - 32768 : ch == 1 ? (i % 2 ? 16384 : -16384)
                                                                : (i * i) % 20011 - 10000);
}

static void write_flac16(const char *path, long frames)
{
    SF_INFO info = { .samplerate = 25600, .channels = 3, .format = SF_FORMAT_FLAC | SF_FORMAT_PCM_16 };
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    if (sf == NULL)
        fail_msg("libsndfile cannot write '%s': %s", path, sf_strerror(NULL));
    short *buf = malloc((size_t)frames * 3 * sizeof *buf);
    assert_non_null(buf);
    for (long i = 0; i < frames; i++)
        for (int c = 0; c < 3; c++)
            buf[3 * i + c] = sample16(c, i);
    assert_int_equal(sf_writef_short(sf, buf, frames), frames);
    free(buf);
    assert_int_equal(sf_close(sf), 0);
}

/* A FLAC recording of 5 cache blocks and a part, read by range: the driver keeps nothing
 * whole (its channels have no data), and every range equals the whole read. */
static void flac_ranges(void **state)
{
    (void)state;
    const char *path = gb_test_path(tmp, "long.flac");
    const long N = 5 * 65536 + 4321;
    write_flac16(path, N);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    gb_recording *whole = gb_io_read_sndfile(path, st.st_size, NULL);
    if (whole == NULL)
        fail_msg("%s", gb_error_message());
    const gb_io_driver *d = NULL;
    gb_io_reader *r = gb_io_open(path, NULL, &d);
    if (r == NULL)
        fail_msg("%s", gb_error_message());
    assert_ptr_equal(d, &gb_io_driver_sndfile);
    assert_int_equal(r->n, 3);
    double *out = malloc(200000 * sizeof *out);
    assert_non_null(out);
    for (size_t i = 0; i < 3; i++) {
        assert_null(r->ch[i].data);   /* read by range, not held */
        assert_int_equal(r->ch[i].length, (size_t)N);
    }
    /* the known integers */
    gb_channel c;
    for (int ch = 0; ch < 3; ch++) {
        assert_int_equal(gb_recording_channel(whole, (size_t)ch, &c), GB_OK);
        assert_int_equal(c.length, (size_t)N);
        for (long k = 0; k < N; k += 7)
            if (c.data[k] != sample16(ch, k) / 32768.0)
                fail_msg("whole read, channel %d sample %ld: %.17g", ch, k, c.data[k]);
    }
    /* side by side at uneven offsets, then backwards, then one long range */
    const size_t starts[] = { 0, 65530, 3, 131071, 327000, 200000, 65536, 1, (size_t)N - 9 };
    for (size_t s = 0; s < sizeof starts / sizeof *starts; s++)
        for (size_t ch = 0; ch < 3; ch++) {
            size_t o = starts[s], len = o + 70001 <= (size_t)N ? 70001 : (size_t)N - o;
            assert_int_equal(gb_io_read_range(r, ch, o, out, len), GB_OK);
            assert_int_equal(gb_recording_channel(whole, ch, &c), GB_OK);
            if (memcmp(out, c.data + o, len * sizeof *out) != 0)
                fail_msg("channel %zu: the range [%zu, %zu) differs from the whole read", ch, o, o + len);
        }
    assert_int_equal(gb_io_read_range(r, 2, 1000, out, 200000), GB_OK);
    assert_int_equal(gb_recording_channel(whole, 2, &c), GB_OK);
    assert_memory_equal(out, c.data + 1000, 200000 * sizeof *out);
    gb_io_close(r);
    free(out);
    /* gb_recording_read (now through the ranges) equals the whole read */
    gb_recording *back = gb_recording_read(path, NULL);
    if (back == NULL)
        fail_msg("%s", gb_error_message());
    for (size_t ch = 0; ch < 3; ch++) {
        gb_channel a;
        assert_int_equal(gb_recording_channel(back, ch, &a), GB_OK);
        assert_int_equal(gb_recording_channel(whole, ch, &c), GB_OK);
        assert_int_equal(a.length, c.length);
        assert_memory_equal(a.data, c.data, c.length * sizeof *c.data);
    }
    gb_recording_destroy(back);
    gb_recording_destroy(whole);
    /* cut in half: the ranged read meets the end STREAMINFO does not know of */
    size_t n;
    unsigned char *buf = slurp(path, &n);
    const char *cut = gb_test_path(tmp, "cut.flac");
    spit(cut, buf, n / 2);
    free(buf);
    assert_null(gb_recording_read(cut, NULL));
    assert_int_equal(gb_error_code(), GB_EDATA);
    if (strstr(gb_error_message(), "is truncated") == NULL)
        fail_msg("%s", gb_error_message());
}

/* a recording with NaN, Inf and uneven values (CSV keeps them all) */
static gb_recording *make_rec(size_t n, int finite)
{
    gb_recording *rec = gb_recording_create();
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
    for (size_t i = 0; i < n; i++) {
        a[i] = sin(0.013 * (double)i) * 3.7e-3;
        b[i] = (double)(i % 25 < 12) * 5.0 - 0.1;
    }
    if (!finite) {
        a[1] = NAN;
        b[2] = -INFINITY;
    }
    assert_int_equal(gb_recording_add_owned(rec, "acc", "m/s^2", 25600.0, a, n), GB_OK);
    assert_int_equal(gb_recording_add_owned(rec, "tach", "V", 25600.0, b, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 1, 25), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "speed_rpm", 1200), GB_OK);
    return rec;
}

/* 1 when b holds a's channels: names, units, rates, ppr and every sample's bits */
static int same(const gb_recording *a, const gb_recording *b)
{
    if (gb_recording_count(a) != gb_recording_count(b))
        return 0;
    for (size_t i = 0; i < gb_recording_count(a); i++) {
        gb_channel x, y;
        gb_recording_channel(a, i, &x);
        gb_recording_channel(b, i, &y);
        if (strcmp(x.name, y.name) != 0 || strcmp(x.unit, y.unit) != 0 || x.sample_rate != y.sample_rate ||
            x.ppr != y.ppr || x.length != y.length ||
            (x.length > 0 && memcmp(x.data, y.data, x.length * sizeof *x.data) != 0))
            return 0;
    }
    return 1;
}

/* 1 when b holds a's metadata: the same keys, numbers and strings */
static int same_meta(const gb_recording *a, const gb_recording *b)
{
    if (gb_recording_meta_count(a) != gb_recording_meta_count(b))
        return 0;
    for (size_t i = 0; i < gb_recording_meta_count(a); i++) {
        int num;
        const char *key = gb_recording_meta_key(a, i, &num);
        double x, y;
        const char *s, *t;
        if (num ? gb_recording_get_meta_number(a, key, &x) != GB_OK ||
                      gb_recording_get_meta_number(b, key, &y) != GB_OK || memcmp(&x, &y, sizeof x) != 0
                : gb_recording_get_meta_string(a, key, &s) != GB_OK ||
                      gb_recording_get_meta_string(b, key, &t) != GB_OK || strcmp(s, t) != 0)
            return 0;
    }
    return 1;
}

/* Flip one bit at each of `count` positions of `victim` (every position when count is 0,
 * else seeded ones plus the first and last 300 bytes), read `path`, and count the
 * outcomes: refused with GB_EDATA naming the file, or read identical to `ref`. */
static void sweep_flips(const char *path, const char *victim, const gb_recording *ref, size_t count,
                        const char *name_in_message, size_t *refused, size_t *harmless)
{
    size_t n;
    unsigned char *orig = slurp(victim, &n);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 13);
    const size_t total = count == 0 ? n : count + 600;
    for (size_t t = 0; t < total; t++) {
        size_t at = count == 0 ? t : t < 300 ? t : t < 600 ? n - 1 - (t - 300)
                                              : (size_t)(gb_test_rng_uniform(&rng) * (double)n);
        if (at >= n)
            continue;
        unsigned bit = (unsigned)(gb_test_rng_uniform(&rng) * 8.0);
        orig[at] ^= (unsigned char)(1u << bit);
        spit(victim, orig, n);
        orig[at] ^= (unsigned char)(1u << bit);
        gb_recording *back = gb_recording_read(path, NULL);
        if (back == NULL) {
            if (gb_error_code() != GB_EDATA && gb_error_code() != GB_ENOINPUT)
                fail_msg("flip of bit %u at byte %zu of '%s': code %d (%s)", bit, at, victim,
                         gb_error_code(), gb_error_message());
            if (strstr(gb_error_message(), name_in_message) == NULL)
                fail_msg("flip at byte %zu: the message does not name '%s': %s", at, name_in_message,
                         gb_error_message());
            (*refused)++;
        } else {
            if (!same(ref, back))
                fail_msg("flip of bit %u at byte %zu of '%s' read with exit 0 and changed samples",
                         bit, at, victim);
            (*harmless)++;
            gb_recording_destroy(back);
        }
    }
    spit(victim, orig, n);
    free(orig);
}

/* Every bit flip of a CSV gearbench wrote is refused: the trailer covers every byte
 * before it, and the directive at the top makes a lost trailer a truncation. */
static void csv_checksum(void **state)
{
    (void)state;
    gb_recording *rec = make_rec(40, 0);
    const char *path = gb_test_path(tmp, "sum.csv");
    assert_int_equal(gb_recording_write(rec, path, NULL), GB_OK);
    gb_recording *back = gb_recording_read(path, NULL);
    if (back == NULL)
        fail_msg("%s", gb_error_message());
    assert_true(same(rec, back));
    gb_recording_destroy(back);
    size_t refused = 0, harmless = 0;
    sweep_flips(path, path, rec, 0, "sum.csv", &refused, &harmless);
    print_message("CSV: %zu flips refused, %zu harmless\n", refused, harmless);
    assert_int_equal(harmless, 0);
    /* truncated anywhere: refused */
    size_t n;
    unsigned char *buf = slurp(path, &n);
    for (size_t cut = 1; cut < n; cut += 97) {
        spit(path, buf, cut);
        assert_null(gb_recording_read(path, NULL));
        if (gb_error_code() != GB_EDATA && gb_error_code() != GB_ENOINPUT)
            fail_msg("cut at %zu: %s", cut, gb_error_message());
    }
    /* text after the trailer */
    spit(path, buf, n);
    FILE *fp = fopen(path, "ab");
    fputs("1,2,3\n", fp);
    fclose(fp);
    assert_null(gb_recording_read(path, NULL));
    assert_non_null(strstr(gb_error_message(), "after the checksum line"));
    free(buf);
    /* a CSV from another tool (numpy.savetxt's layout: no directive, no trailer) */
    const char *plain = gb_test_path(tmp, "numpy.csv");
    fp = fopen(plain, "w");
    fputs("# written by numpy.savetxt\ntime_s,a\n", fp);
    for (int k = 0; k < 100; k++)
        fprintf(fp, "%.18e,%.18e\n", k / 1000.0, k * 0.25);
    fclose(fp);
    back = gb_recording_read(plain, NULL);
    if (back == NULL)
        fail_msg("%s", gb_error_message());
    gb_channel c;
    assert_int_equal(gb_recording_channel(back, 0, &c), GB_OK);
    assert_int_equal(c.length, 100);
    assert_true(c.data[99] == 99 * 0.25);
    gb_recording_destroy(back);
    gb_recording_destroy(rec);
}

/* WAV and FLAC + sidecar: every flip of the audio or of the sidecar is refused or
 * reads the same samples. */
static void audio_checksum(void **state)
{
    (void)state;
    static const char *const names[] = { "sum.wav", "sum.flac" };
    for (size_t f = 0; f < 2; f++) {
        gb_recording *rec = make_rec(1000, 1);
        const char *p = gb_test_path(tmp, names[f]);
        char path[4096], sidecar[4200];
        snprintf(path, sizeof path, "%s", p);
        snprintf(sidecar, sizeof sidecar, "%s.channels", path);
        assert_int_equal(gb_recording_write(rec, path, NULL), GB_OK);
        gb_recording *back = gb_recording_read(path, NULL);
        if (back == NULL)
            fail_msg("%s", gb_error_message());
        gb_recording *ref = back;   /* FLAC is quantised: its own first read is the reference */
        size_t refused = 0, harmless = 0;
        sweep_flips(path, path, ref, 300, names[f], &refused, &harmless);
        sweep_flips(path, sidecar, ref, 0, names[f], &refused, &harmless);
        print_message("%s: %zu flips refused, %zu harmless\n", names[f], refused, harmless);
        /* the audio cut short */
        size_t n;
        unsigned char *buf = slurp(path, &n);
        spit(path, buf, n - 1);
        assert_null(gb_recording_read(path, NULL));
        assert_int_equal(gb_error_code(), GB_EDATA);
        spit(path, buf, n);
        free(buf);
        /* cut before its checksum line (its first line says one follows): refused, even
         * when the cut leaves every channel line whole */
        buf = slurp(sidecar, &n);
        unsigned char *last = (unsigned char *)strstr((char *)buf, "# gearbench-crc32 ");
        assert_non_null(last);
        spit(sidecar, buf, (size_t)(last - buf));
        assert_null(gb_recording_read(path, NULL));
        assert_int_equal(gb_error_code(), GB_EDATA);
        assert_non_null(strstr(gb_error_message(), "lacks its checksum line"));
        /* without the checksum line and with the first line of a sidecar written before
         * (or by hand): read as before */
        unsigned char *eol = (unsigned char *)strchr((char *)buf, '\n');
        assert_non_null(eol);
        FILE *old = fopen(sidecar, "wb");
        assert_non_null(old);
        fprintf(old, "# name unit scale ppr (written by gearbench with '%s')", names[f]);
        fwrite(eol, 1, (size_t)(last - eol), old);
        fclose(old);
        free(buf);
        back = gb_recording_read(path, NULL);
        if (back == NULL)
            fail_msg("%s", gb_error_message());
        assert_true(same(ref, back));
        gb_recording_destroy(back);
        gb_recording_destroy(ref);
        gb_recording_destroy(rec);
    }
}

/* gb_recording_writer to CSV, WAV, W64, MAT v5 and UFF58: channels appended in uneven
 * pieces and in turn give the bytes gb_recording_write gives (the metadata, which comes
 * last, in the CSV's head and in UFF's datasets); TDMS the same recording; FLAC (its
 * scale each channel's peak, so encoded at finish from a scratch file) the same bytes. */
static void row_writers(void **state)
{
    (void)state;
    const size_t N = 70001;
    gb_recording *rec = make_rec(N, 0);
    static const char *const names[] = { "whole.csv", "whole.wav", "whole.w64", "whole.mat", "whole.uff",
                                         "whole.tdms" };
    for (size_t f = 0; f < 6; f++) {
        char whole[4096], part[4096];
        snprintf(whole, sizeof whole, "%s", gb_test_path(tmp, names[f]));
        snprintf(part, sizeof part, "%s", gb_test_path(tmp, names[f] + 1));   /* "hole.csv" */
        const gb_recording *r = rec;
        assert_int_equal(gb_recording_write(r, whole, NULL), GB_OK);
        gb_recording_writer *w = gb_recording_writer_create(part, NULL);
        if (w == NULL)
            fail_msg("%s", gb_error_message());
        gb_channel a, b;
        gb_recording_channel(r, 0, &a);
        gb_recording_channel(r, 1, &b);
        assert_int_equal(gb_recording_writer_add(w, a.name, a.unit, a.sample_rate, a.ppr, N), GB_OK);
        assert_int_equal(gb_recording_writer_add(w, b.name, b.unit, b.sample_rate, b.ppr, N), GB_OK);
        size_t ia = 0, ib = 0;
        gb_test_rng rng;
        gb_test_rng_seed(&rng, 7 + f);
        while (ia < N || ib < N) {
            size_t ma = (size_t)(gb_test_rng_uniform(&rng) * 9000.0), mb = (size_t)(gb_test_rng_uniform(&rng) * 9000.0);
            ma = ma < N - ia ? ma : N - ia;
            mb = mb < N - ib ? mb : N - ib;
            assert_int_equal(gb_recording_writer_append(w, 0, a.data + ia, ma), GB_OK);
            assert_int_equal(gb_recording_writer_append(w, 1, b.data + ib, mb), GB_OK);
            ia += ma;
            ib += mb;
        }
        assert_int_equal(gb_recording_writer_append(w, 1, b.data, 1), GB_EINVAL);
        if (gb_recording_writer_finish(w, r) != GB_OK)
            fail_msg("%s", gb_error_message());
        if (f == 5) {
            /* TDMS: a segment per block, not one per channel: the same recording read back */
            gb_recording *r1 = gb_recording_read(whole, NULL), *r2 = gb_recording_read(part, NULL);
            if (r1 == NULL || r2 == NULL)
                fail_msg("%s", gb_error_message());
            assert_true(same(r, r1) && same(r, r2) && same_meta(r, r2));
            gb_recording_destroy(r1);
            gb_recording_destroy(r2);
            continue;
        }
        size_t n1, n2;
        unsigned char *x1 = slurp(whole, &n1), *x2 = slurp(part, &n2);
        assert_int_equal(n1, n2);
        assert_memory_equal(x1, x2, n1);
        free(x1);
        free(x2);
    }
    /* a channel short of its length: refused, nothing written */
    const char *shortp = gb_test_path(tmp, "short.csv");
    gb_recording_writer *w = gb_recording_writer_create(shortp, NULL);
    assert_non_null(w);
    assert_int_equal(gb_recording_writer_add(w, "a", "V", 100.0, 0, 10), GB_OK);
    double z[10] = { 0 };
    assert_int_equal(gb_recording_writer_append(w, 0, z, 9), GB_OK);
    assert_int_equal(gb_recording_writer_finish(w, NULL), GB_EINVAL);
    struct stat st;
    assert_int_not_equal(stat(shortp, &st), 0);
    /* FLAC, a block at a time through its scratch file: the whole writer's audio bytes
     * (the same peaks, so the same scales); a NaN is refused as it comes */
    gb_recording *fin = make_rec(N, 1);
    char wf[4096], pf[4096];
    snprintf(wf, sizeof wf, "%s", gb_test_path(tmp, "whole.flac"));
    snprintf(pf, sizeof pf, "%s", gb_test_path(tmp, "part.flac"));
    assert_int_equal(gb_recording_write(fin, wf, NULL), GB_OK);
    w = gb_recording_writer_create(pf, NULL);
    assert_non_null(w);
    gb_channel fa, fb;
    gb_recording_channel(fin, 0, &fa);
    gb_recording_channel(fin, 1, &fb);
    assert_int_equal(gb_recording_writer_add(w, fa.name, fa.unit, fa.sample_rate, fa.ppr, N), GB_OK);
    assert_int_equal(gb_recording_writer_add(w, fb.name, fb.unit, fb.sample_rate, fb.ppr, N), GB_OK);
    for (size_t o = 0; o < N; o += 5000) {
        size_t m = N - o < 5000 ? N - o : 5000;
        assert_int_equal(gb_recording_writer_append(w, 0, fa.data + o, m), GB_OK);
        assert_int_equal(gb_recording_writer_append(w, 1, fb.data + o, m), GB_OK);
    }
    if (gb_recording_writer_finish(w, fin) != GB_OK)
        fail_msg("%s", gb_error_message());
    size_t n1, n2;
    unsigned char *x1 = slurp(wf, &n1), *x2 = slurp(pf, &n2);
    assert_int_equal(n1, n2);
    assert_memory_equal(x1, x2, n1);
    free(x1);
    free(x2);
    gb_recording *back = gb_recording_read(pf, NULL);
    if (back == NULL)
        fail_msg("%s", gb_error_message());
    gb_recording_destroy(back);
    gb_recording_destroy(fin);
    w = gb_recording_writer_create(gb_test_path(tmp, "x.flac"), NULL);
    assert_non_null(w);
    assert_int_equal(gb_recording_writer_add(w, "a", "V", 100.0, 0, 10), GB_OK);
    z[3] = NAN;
    assert_int_equal(gb_recording_writer_append(w, 0, z, 10), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "NaN/Inf at sample 3"));
    gb_recording_writer_abort(w);
    assert_int_not_equal(stat(gb_test_path(tmp, "x.flac"), &st), 0);
    gb_recording_destroy(rec);
}

/* One bit flipped at every byte of `path` (seeded bit): refused with GB_EDATA or
 * GB_ENOINPUT, or - only for flips in [lo, hi) - read identical to ref (channels and
 * metadata). *refused, *harmless count them. */
static size_t flip_stride = 1;   /* every byte; mat73_checksums: every 5th (the test's time) */

static void flip_every_byte(const char *path, const char *shown, const gb_recording *ref, size_t lo,
                            size_t hi, size_t *refused, size_t *harmless)
{
    size_t n;
    unsigned char *orig = slurp(path, &n);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 29);
    for (size_t at = 0; at < n; at += flip_stride) {
        unsigned bit = (unsigned)(gb_test_rng_uniform(&rng) * 8.0);
        orig[at] ^= (unsigned char)(1u << bit);
        spit(path, orig, n);
        orig[at] ^= (unsigned char)(1u << bit);
        gb_error_clear();
        gb_recording *back = gb_recording_read(path, NULL);
        if (back == NULL) {
            if (gb_error_code() != GB_EDATA && gb_error_code() != GB_ENOINPUT)
                fail_msg("%s: flip of bit %u at byte %zu: code %d (%s)", shown, bit, at, gb_error_code(),
                         gb_error_message());
            (*refused)++;
            continue;
        }
        if (!same(ref, back) || !same_meta(ref, back))
            fail_msg("%s: flip of bit %u at byte %zu read with exit 0 and a change", shown, bit, at);
        if (at < lo || at >= hi)
            fail_msg("%s: flip of bit %u at byte %zu (outside bytes %zu-%zu) was not detected", shown, bit,
                     at, lo, hi);
        (*harmless)++;
        gb_recording_destroy(back);
    }
    spit(path, orig, n);
    free(orig);
}

/* MAT v5, TDMS and UFF58 (ASCII and 58b) as gearbench writes them: the CRC-32 in the MAT
 * header text, the TDMS checksum segment, the UFF trailer dataset. Every flip is refused
 * (MAT: but in the 116 bytes of header text no reader reads, which read the same file);
 * every cut is refused; a file without the checksum (the trailer cut off along with the
 * directive, as another writer's) reads as before. */
static void format_checksums(void **state)
{
    (void)state;
    static const char *const names[] = { "sum.mat", "sum.tdms", "sum.uff", "sumb.uff" };
    for (size_t f = 0; f < 4; f++) {
        gb_recording *rec = make_rec(150, 1);
        assert_int_equal(gb_recording_set_meta_string(rec, "description", "run 3"), GB_OK);
        char path[4096];
        snprintf(path, sizeof path, "%s", gb_test_path(tmp, names[f]));
        gb_write_options wo = { .uff_binary = f == 3, .deflate_level = -1 };
        if (gb_recording_write(rec, path, &wo) != GB_OK)
            fail_msg("%s: %s", names[f], gb_error_message());
        gb_recording *ref = gb_recording_read(path, NULL);
        if (ref == NULL)
            fail_msg("%s: %s", names[f], gb_error_message());
        if (f < 2)   /* UFF keeps no ppr (and ASCII rounds to 13 digits) */
            assert_true(same(rec, ref) && same_meta(rec, ref));
        size_t refused = 0, harmless = 0;
        flip_every_byte(path, names[f], ref, 0, f == 0 ? 116 : 0, &refused, &harmless);
        print_message("%s: %zu flips refused, %zu harmless\n", names[f], refused, harmless);
        size_t n;
        unsigned char *buf = slurp(path, &n);
        for (size_t cut = 1; cut < n; cut += 7) {
            spit(path, buf, cut);
            gb_error_clear();
            gb_recording *back = gb_recording_read(path, NULL);
            if (back != NULL || (gb_error_code() != GB_EDATA && gb_error_code() != GB_ENOINPUT))
                fail_msg("%s cut at %zu of %zu: %s", names[f], cut, n, back ? "read" : gb_error_message());
        }
        /* the message of a flipped sample */
        buf[n / 2] ^= 4;
        spit(path, buf, n);
        assert_null(gb_recording_read(path, NULL));
        assert_int_equal(gb_error_code(), GB_EDATA);
        if (strstr(gb_error_message(), "checksum mismatch") == NULL)
            fail_msg("%s: %s", names[f], gb_error_message());
        buf[n / 2] ^= 4;
        free(buf);
        gb_recording_destroy(ref);
        gb_recording_destroy(rec);
    }
}

/* MAT v7.3 as gearbench writes it (mat73_writer.c): HDF5 1.8 objects (checksummed
 * superblock and object headers), the small variables compact (inside their object
 * header), each channel's chunks Fletcher-32 checksummed. It reads back to the same
 * channels and metadata (double and single); every flipped bit is refused or reads the
 * same recording (the 512-byte user block, and the unused slots of HDF5's chunk index,
 * which no reader reads); every cut is refused. */
static void mat73_checksums(void **state)
{
    (void)state;
    for (int f32 = 0; f32 < 2; f32++) {
        gb_recording *rec = make_rec(150, 1);
        assert_int_equal(gb_recording_set_meta_string(rec, "description", "run 3"), GB_OK);
        assert_int_equal(gb_recording_set_meta_string(rec, "empty", ""), GB_OK);
        char path[4096];
        snprintf(path, sizeof path, "%s", gb_test_path(tmp, "sum73.mat"));
        gb_write_options wo = { .mat_version = 73, .deflate_level = -1, .float32 = f32 };
        if (gb_recording_write(rec, path, &wo) != GB_OK)
            fail_msg("v7.3: %s", gb_error_message());
        gb_recording *ref = gb_recording_read(path, NULL);
        if (ref == NULL)
            fail_msg("v7.3: %s", gb_error_message());
        assert_true(same_meta(rec, ref));
        if (!f32) {
            assert_true(same(rec, ref));
        } else {
            /* single: each sample the nearest float */
            for (size_t i = 0; i < gb_recording_count(rec); i++) {
                gb_channel x, y;
                gb_recording_channel(rec, i, &x);
                gb_recording_channel(ref, i, &y);
                assert_string_equal(x.name, y.name);
                assert_string_equal(x.unit, y.unit);
                assert_true(x.sample_rate == y.sample_rate && x.ppr == y.ppr && x.length == y.length);
                for (size_t k = 0; k < x.length; k++)
                    assert_true(y.data[k] == (double)(float)x.data[k]);
            }
        }
        if (f32) {   /* the flips once: the layout is the same */
            gb_recording_destroy(ref);
            gb_recording_destroy(rec);
            continue;
        }
        size_t n;
        unsigned char *buf = slurp(path, &n);
        size_t refused = 0, harmless = 0;
        flip_stride = 5;
        flip_every_byte(path, "sum73.mat", ref, 0, n, &refused, &harmless);
        flip_stride = 1;
        print_message("sum73.mat (%zu bytes): %zu flips refused, %zu harmless\n", n, refused, harmless);
        for (size_t cut = 1; cut < n; cut += 37) {
            spit(path, buf, cut);
            gb_error_clear();
            gb_recording *back = gb_recording_read(path, NULL);
            if (back != NULL || (gb_error_code() != GB_EDATA && gb_error_code() != GB_ENOINPUT))
                fail_msg("sum73.mat cut at %zu of %zu: %s", cut, n, back ? "read" : gb_error_message());
        }
        free(buf);
        gb_recording_destroy(ref);
        gb_recording_destroy(rec);
    }
}


/* MAT v4 as gearbench writes it (mat4_writer.c): the announcement first, the CRC-32 of
 * every byte before it last (checksum.h). It reads back as the recording (double, and
 * single as the nearest floats); the writer fed in uneven blocks writes the same bytes as
 * the whole write; every flipped bit is refused (no byte is outside the sum: the
 * trailer's header and name are compared, its value is the sum); every cut is refused;
 * the trailer cut off is refused as missing; without both variables (another writer's
 * file) it reads as before; a channel or key named as the checksum's variables is
 * refused at write. */
static void mat4_checksums(void **state)
{
    (void)state;
    enum { N = 150 };
    gb_recording *rec = make_rec(N, 1);
    assert_int_equal(gb_recording_set_meta_string(rec, "description", "run 3"), GB_OK);
    char path[4096];
    snprintf(path, sizeof path, "%s", gb_test_path(tmp, "sum4.mat"));
    gb_write_options wo = { .mat_version = 4, .deflate_level = -1 };
    if (gb_recording_write(rec, path, &wo) != GB_OK)
        fail_msg("v4: %s", gb_error_message());
    gb_recording *ref = gb_recording_read(path, NULL);
    if (ref == NULL)
        fail_msg("v4: %s", gb_error_message());
    assert_true(same(rec, ref) && same_meta(rec, ref));
    size_t n;
    unsigned char *buf = slurp(path, &n);
    /* the layout: the announcement at byte 0, the trailer's name 44 bytes from the end */
    assert_memory_equal(buf + 20, "gearbench_checksum", 19);
    assert_memory_equal(buf + n - 44 + 20, "gearbench_crc32", 16);

    /* streamed in uneven blocks: the same bytes */
    char part[4096];
    snprintf(part, sizeof part, "%s", gb_test_path(tmp, "part4.mat"));
    gb_recording_writer *w = gb_recording_writer_create(part, &wo);
    assert_non_null(w);
    gb_channel a, b;
    gb_recording_channel(rec, 0, &a);
    gb_recording_channel(rec, 1, &b);
    assert_int_equal(gb_recording_writer_add(w, a.name, a.unit, a.sample_rate, a.ppr, N), GB_OK);
    assert_int_equal(gb_recording_writer_add(w, b.name, b.unit, b.sample_rate, b.ppr, N), GB_OK);
    for (size_t o = 0; o < N; o += 37) {
        size_t m = N - o < 37 ? N - o : 37;
        assert_int_equal(gb_recording_writer_append(w, 1, b.data + o, m), GB_OK);
    }
    for (size_t o = 0; o < N; o += 11) {
        size_t m = N - o < 11 ? N - o : 11;
        assert_int_equal(gb_recording_writer_append(w, 0, a.data + o, m), GB_OK);
    }
    if (gb_recording_writer_finish(w, rec) != GB_OK)
        fail_msg("%s", gb_error_message());
    size_t n2;
    unsigned char *p2 = slurp(part, &n2);
    assert_int_equal(n, n2);
    assert_memory_equal(buf, p2, n);
    free(p2);

    size_t refused = 0, harmless = 0;
    flip_every_byte(path, "sum4.mat", ref, 0, 0, &refused, &harmless);
    print_message("sum4.mat (%zu bytes): %zu flips refused, %zu harmless\n", n, refused, harmless);
    assert_int_equal(refused, n);
    size_t cuts = 0;
    for (size_t cut = 1; cut < n; cut += 7, cuts++) {
        spit(path, buf, cut);
        gb_error_clear();
        gb_recording *back = gb_recording_read(path, NULL);
        if (back != NULL || (gb_error_code() != GB_EDATA && gb_error_code() != GB_ENOINPUT))
            fail_msg("sum4.mat cut at %zu of %zu: %s", cut, n, back ? "read" : gb_error_message());
    }
    print_message("sum4.mat: %zu cuts refused\n", cuts);
    /* the messages: a flipped sample, the trailer cut off */
    buf[n / 2] ^= 4;
    spit(path, buf, n);
    assert_null(gb_recording_read(path, NULL));
    assert_int_equal(gb_error_code(), GB_EDATA);
    if (strstr(gb_error_message(), "checksum mismatch") == NULL || strstr(gb_error_message(), "sum4.mat") == NULL)
        fail_msg("%s", gb_error_message());
    buf[n / 2] ^= 4;
    spit(path, buf, n - 44);
    assert_null(gb_recording_read(path, NULL));
    assert_int_equal(gb_error_code(), GB_EDATA);
    if (strstr(gb_error_message(), "'gearbench_crc32' is missing") == NULL)
        fail_msg("%s", gb_error_message());
    /* neither variable, as another writer's file: read as before, the same recording */
    const size_t first = 20 + 19 + (sizeof "crc32 of every byte before the last variable, gearbench_crc32" - 1);
    spit(path, buf + first, n - 44 - first);
    gb_recording *other = gb_recording_read(path, NULL);
    if (other == NULL)
        fail_msg("without the checksum: %s", gb_error_message());
    assert_true(same(rec, other) && same_meta(rec, other));
    gb_recording_destroy(other);
    free(buf);

    /* single: each sample the nearest float */
    wo.float32 = 1;
    assert_int_equal(gb_recording_write(rec, path, &wo), GB_OK);
    gb_recording *f32 = gb_recording_read(path, NULL);
    if (f32 == NULL)
        fail_msg("v4 single: %s", gb_error_message());
    for (size_t i = 0; i < gb_recording_count(rec); i++) {
        gb_channel x, y;
        gb_recording_channel(rec, i, &x);
        gb_recording_channel(f32, i, &y);
        assert_string_equal(x.name, y.name);
        assert_string_equal(x.unit, y.unit);
        assert_true(x.sample_rate == y.sample_rate && x.ppr == y.ppr && x.length == y.length);
        for (size_t k = 0; k < x.length; k++)
            assert_true(y.data[k] == (double)(float)x.data[k]);
    }
    gb_recording_destroy(f32);
    wo.float32 = 0;

    /* the checksum's names are the layout's */
    assert_int_equal(gb_recording_set_meta_number(rec, "gearbench_crc32", 1.0), GB_OK);
    assert_int_equal(gb_recording_write(rec, path, &wo), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "gearbench_crc32"));
    gb_recording_destroy(ref);
    gb_recording_destroy(rec);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(flac_ranges),
        cmocka_unit_test(csv_checksum),
        cmocka_unit_test(audio_checksum),
        cmocka_unit_test(row_writers),
        cmocka_unit_test(format_checksums),
        cmocka_unit_test(mat73_checksums),
        cmocka_unit_test(mat4_checksums),
    };
    return cmocka_run_group_tests_name("recording_checksum", tests, setup, teardown);
}
