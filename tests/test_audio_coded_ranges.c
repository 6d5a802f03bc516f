/* Ogg Vorbis and MPEG layer III read by range (src/io/recording_sndfile.c, the ranged
 * reader; docs/io.md "Memory"): files written here through libsndfile, read range by
 * range (channels side by side in windows that straddle the 64 Ki-frame cache, backward,
 * at random, whole) to the bits of libsndfile's own forward read of the whole file (the
 * whole reader's values; no sidecar, so a scale of 1). A stream whose frame count claims
 * more than it holds (a cut Ogg file's granule positions are those of its pages, so cut
 * an MPEG file: its estimate) is read whole, as before: its length is what decodes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "../src/io/driver.h"

#include <math.h>
#include <sndfile.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *tmp;

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

/* a file of nch channels of tones and noise, 16-bit counts handed to the encoder */
static void write_coded(const char *path, int format, int rate, int nch, size_t frames)
{
    SF_INFO info = { .samplerate = rate, .channels = nch, .format = format };
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    if (sf == NULL)
        fail_msg("cannot write %s: %s", path, sf_strerror(NULL));
    enum { B = 4096 };
    short *b = malloc((size_t)B * (size_t)nch * sizeof *b);
    uint64_t s = 12345;
    for (size_t f = 0; f < frames; f += B) {
        const size_t m = frames - f < B ? frames - f : B;
        for (size_t k = 0; k < m; k++)
            for (int c = 0; c < nch; c++) {
                s = s * 6364136223846793005ull + 1442695040888963407ull;
                const double t = (double)(f + k) / rate, noise = ((double)(s >> 40) / 16777216.0 - 0.5) * 0.05;
                b[k * (size_t)nch + (size_t)c] =
                    (short)lrint(12000.0 * (sin(2 * M_PI * (150.0 + 70.0 * c) * t) + noise));
            }
        assert_int_equal(sf_writef_short(sf, b, (sf_count_t)m), (sf_count_t)m);
    }
    free(b);
    sf_close(sf);
}

/* libsndfile's forward read of every frame: x[c][frames] */
static double **forward(const char *path, size_t *frames, int *nch)
{
    SF_INFO info = { 0 };
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    assert_non_null(sf);
    *nch = info.channels;
    size_t cap = 1 << 16, n = 0;
    double **x = calloc((size_t)info.channels, sizeof *x);
    for (int c = 0; c < info.channels; c++)
        x[c] = malloc(cap * sizeof **x);
    double *b = malloc(4096 * (size_t)info.channels * sizeof *b);
    sf_count_t got;
    while ((got = sf_readf_double(sf, b, 4096)) > 0) {
        if (n + (size_t)got > cap) {
            cap *= 2;
            for (int c = 0; c < info.channels; c++)
                x[c] = realloc(x[c], cap * sizeof **x);
        }
        for (sf_count_t k = 0; k < got; k++)
            for (int c = 0; c < info.channels; c++)
                x[c][n + (size_t)k] = b[(size_t)k * (size_t)info.channels + (size_t)c];
        n += (size_t)got;
    }
    free(b);
    sf_close(sf);
    *frames = n;
    return x;
}

static void check(gb_io_reader *r, size_t c, const double *want, size_t o, size_t len, const char *path)
{
    static double buf[200000];
    assert_true(len <= sizeof buf / sizeof *buf);
    if (gb_io_read_range(r, c, o, buf, len) != GB_OK)
        fail_msg("%s channel %zu [%zu, +%zu): %s", path, c, o, len, gb_error_message());
    if (memcmp(buf, want + o, len * sizeof *buf) != 0)
        fail_msg("%s channel %zu [%zu, +%zu) differs from the forward read", path, c, o, len);
}

static void ranges_equal_the_forward_read(const char *path)
{
    size_t n;
    int nch;
    double **x = forward(path, &n, &nch);
    gb_io_reader *r = gb_io_open(path, NULL, NULL);
    if (r == NULL)
        fail_msg("%s: %s", path, gb_error_message());
    assert_int_equal(r->n, (size_t)nch);
    for (size_t c = 0; c < r->n; c++)
        assert_int_equal(r->ch[c].length, n);
    const size_t W = 65553;
    for (int pass = 0; pass < 2; pass++)         /* twice from the start, as the tach's passes */
        for (size_t o = 0; o < n; o += W)
            for (size_t c = 0; c < r->n; c++)
                check(r, c, x[c], o, n - o < W ? n - o : W, path);
    for (size_t e = n; e > 0;) {                 /* backward */
        const size_t len = e < 30000 ? e : 30000;
        check(r, 1, x[1], e - len, len, path);
        e -= len;
    }
    uint64_t s = 99;
    for (int k = 0; k < 60; k++) {               /* at random */
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        const size_t o = (size_t)(s >> 33) % n, c = (size_t)(s >> 20) % r->n;
        const size_t len = k % 2 ? 1 : (n - o < 100000 ? n - o : 100000);
        check(r, c, x[c], o, len, path);
    }
    for (size_t c = 0; c < r->n; c++) {
        double *w = NULL;
        assert_int_equal(gb_io_load(r, c, &w), GB_OK);
        assert_memory_equal(w, x[c], n * sizeof *w);
        free(w);
    }
    gb_io_close(r);
    for (int c = 0; c < nch; c++)
        free(x[c]);
    free(x);
}

static void ogg_vorbis(void **state)
{
    (void)state;
    const char *p = gb_test_path(tmp, "coded.ogg");
    write_coded(p, SF_FORMAT_OGG | SF_FORMAT_VORBIS, 25600, 3, 400000);
    ranges_equal_the_forward_read(p);
}

static void mpeg_layer3(void **state)
{
    (void)state;
    char p[1024];
    snprintf(p, sizeof p, "%s", gb_test_path(tmp, "coded.mp3"));
    write_coded(p, SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III, 24000, 2, 400000);
    ranges_equal_the_forward_read(p);
    /* cut to 60 %: whatever the claim, the channel is what decodes, read whole or not */
    FILE *in = fopen(p, "rb");
    assert_non_null(in);
    fseek(in, 0, SEEK_END);
    const long size = ftell(in);
    rewind(in);
    unsigned char *b = malloc((size_t)size);
    assert_int_equal(fread(b, 1, (size_t)size, in), (size_t)size);
    fclose(in);
    char q[1024];
    snprintf(q, sizeof q, "%s", gb_test_path(tmp, "cut.mp3"));
    FILE *out = fopen(q, "wb");
    assert_non_null(out);
    assert_int_equal(fwrite(b, 1, (size_t)(size * 6 / 10), out), (size_t)(size * 6 / 10));
    fclose(out);
    free(b);
    size_t n;
    int nch;
    double **x = forward(q, &n, &nch);
    gb_recording *rec = gb_recording_read(q, NULL);
    if (rec != NULL) {
        gb_channel ch;
        assert_int_equal(gb_recording_channel(rec, 0, &ch), GB_OK);
        assert_int_equal(ch.length, n);
        assert_memory_equal(ch.data, x[0], n * sizeof *x[0]);
        gb_recording_destroy(rec);
    } else {
        assert_int_equal(gb_error_code(), GB_EDATA);   /* a claim the stream cannot keep */
    }
    for (int c = 0; c < nch; c++)
        free(x[c]);
    free(x);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ogg_vorbis),
        cmocka_unit_test(mpeg_layer3),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
