/* gb_chain_run and gb_chain_run_file on several threads (docs/angle.md "Both cores"):
 * every output array of the chain on 2 (and 3, and "all") threads must be the bytes of
 * the chain on one (memcmp), in memory and from a deflated HDF5 file, for the TSA path
 * and with the angle signals kept, with a fine grid (M > S) and without (M = S), from a
 * WAV file (its windows read one thread at a time), with
 * channels at two rates (two resampler slots); a NaN in one channel fails naming it
 * whatever the threads; jobs < 0 is refused. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "recording_fixtures.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"

#include <math.h>
#include <sndfile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0
#define DUR 3.0
#define F0 20.0

static double theta_true(double t)
{
    return 2.0 * M_PI * F0 * (t + 0.02 / (2.0 * M_PI * 1.3) * sin(2.0 * M_PI * 1.3 * t));
}

static char *tmp;
static char *h5path, *wavpath;

/* tachs, five 25.6 kHz channels of orders + a line + noise, two at 12.8 kHz */
static gb_recording *make_recording(void)
{
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    const size_t n = (size_t)(DUR * FS);
    gb_test_add_tachs(rec, theta_true, n, FS, 1);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 11);
    for (int c = 0; c < 7; c++) {
        const int slow = c >= 5;
        const double fs = slow ? FS / 2.0 : FS;
        const size_t len = slow ? n / 2 : n;
        for (size_t i = 0; i < len; i++) {
            const double t = (double)i / fs, th = theta_true(t);
            x[i] = (1.0 + 0.1 * c) * cos(th + 0.3 * c) + 0.3 * cos((c + 2) * th) +
                   0.2 * cos(2.0 * M_PI * 50.0 * t) + 0.05 * gb_test_rng_normal(&rng);
        }
        char name[32];
        snprintf(name, sizeof name, "acc%d", c);
        assert_int_equal(gb_recording_add(rec, name, "m/s2", fs, x, len), GB_OK);
    }
    free(x);
    return rec;
}

/* The channels of the 25.6 kHz rate (the tachs and acc0..acc4) as a 64-bit float WAV
 * with its .channels sidecar: read in ranges through a cache of interleaved frames,
 * which the chain's threads read one at a time. 0 on success. */
static int write_wav(const gb_recording *rec)
{
    wavpath = strdup(gb_test_path(tmp, "jobs.wav"));
    char side[4200];
    snprintf(side, sizeof side, "%s.channels", wavpath);
    FILE *fp = fopen(side, "w");
    if (fp == NULL)
        return 1;
    gb_channel ch[7];
    size_t n = 0;
    for (size_t i = 0; i < gb_recording_count(rec) && n < 7; i++) {
        gb_recording_channel(rec, i, &ch[n]);
        if (ch[n].sample_rate == FS) {
            fprintf(fp, "%s %s 1 %d\n", ch[n].name, ch[n].unit[0] ? ch[n].unit : "-", ch[n].ppr);
            n++;
        }
    }
    fclose(fp);
    SF_INFO info = { .samplerate = (int)FS, .channels = (int)n, .format = SF_FORMAT_WAV | SF_FORMAT_DOUBLE };
    SNDFILE *sf = sf_open(wavpath, SFM_WRITE, &info);
    if (sf == NULL)
        return 1;
    double frame[7];
    int ok = 1;
    for (size_t k = 0; ok && k < ch[0].length; k++) {
        for (size_t c = 0; c < n; c++)
            frame[c] = ch[c].data[k];
        ok = sf_writef_double(sf, frame, 1) == 1;
    }
    return sf_close(sf) == 0 && ok ? 0 : 1;
}

static int setup(void **state)
{
    tmp = gb_test_tmpdir();
    gb_recording *rec = make_recording();
    h5path = strdup(gb_test_path(tmp, "jobs.h5"));
    gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = 1, .deflate_level = -1 };
    assert_int_equal(gb_recording_write(rec, h5path, &wo), GB_OK);
    *state = rec;
    return tmp == NULL || rec == NULL || write_wav(rec);
}

static int teardown(void **state)
{
    gb_recording_destroy(*state);
    gb_test_rmtree(tmp);
    free(tmp);
    free(h5path);
    free(wavpath);
    return 0;
}

/* every array and number of b has the bytes of a's */
static void assert_same_bits(const gb_chain_result *a, const gb_chain_result *b)
{
    assert_int_equal(a->n_channels, b->n_channels);
    assert_int_equal(a->revolutions, b->revolutions);
    assert_int_equal(a->samples_per_rev, b->samples_per_rev);
    assert_memory_equal(&a->mean_rpm, &b->mean_rpm, sizeof a->mean_rpm);
    assert_memory_equal(&a->theta_start, &b->theta_start, sizeof a->theta_start);
    const size_t S = a->samples_per_rev, n = a->revolutions * S;
    assert_true((a->t_query == NULL) == (b->t_query == NULL));
    if (a->t_query != NULL)
        assert_int_equal(memcmp(a->t_query, b->t_query, n * sizeof *a->t_query), 0);
    for (size_t i = 0; i < a->n_channels; i++) {
        const gb_chain_channel *x = &a->channels[i], *y = &b->channels[i];
        assert_string_equal(x->name, y->name);
        assert_int_equal(memcmp(x->tsa, y->tsa, S * sizeof *x->tsa), 0);
        assert_int_equal(memcmp(x->orders, y->orders, S / 2 * sizeof *x->orders), 0);
        assert_memory_equal(&x->index, &y->index, sizeof x->index);
        assert_true((x->angle == NULL) == (y->angle == NULL));
        if (x->angle != NULL)
            assert_int_equal(memcmp(x->angle, y->angle, n * sizeof *x->angle), 0);
    }
}

static gb_chain_result *run(const gb_recording *rec, size_t S, int keep, int jobs, int from_file)
{
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    opt.samples_per_rev = S;
    opt.keep_angle_signals = keep;
    opt.jobs = jobs;
    gb_chain_result *res = from_file ? gb_chain_run_file(from_file == 2 ? wavpath : h5path, NULL, &opt)
                                     : gb_chain_run(rec, &opt);
    if (res == NULL)
        print_error("chain (S %zu, keep %d, jobs %d, file %d): %s\n", S, keep, jobs, from_file,
                    gb_error_message());
    assert_non_null(res);
    assert_int_equal(res->n_channels, from_file == 2 ? 5 : 7);
    return res;
}

/* in memory, from the HDF5 file (read in parallel) and from the WAV file (read under
 * the chain's lock); S = 64: a fine grid of M > S points; S = 2048: M = S at 1200 rpm
 * and 25.6 kHz */
static void test_threads_same_bits(void **state)
{
    const gb_recording *rec = *state;
    const size_t spr[2] = { 64, 2048 };
    for (int f = 0; f < 3; f++) {
        for (int s = 0; s < 2; s++) {
            for (int keep = 0; keep < 2; keep++) {
                gb_chain_result *one = run(rec, spr[s], keep, 1, f);
                const int jobs[3] = { 2, 3, 0 };
                for (int j = 0; j < 3; j++) {
                    gb_chain_result *many = run(rec, spr[s], keep, jobs[j], f);
                    assert_same_bits(one, many);
                    gb_chain_result_destroy(many);
                }
                gb_chain_result_destroy(one);
            }
        }
    }
}

/* the file and the recording in memory give the same bits on two threads too */
static void test_file_equals_memory_two_threads(void **state)
{
    gb_recording *rec = gb_recording_read(h5path, NULL);
    assert_non_null(rec);
    gb_chain_result *a = run(rec, 1024, 0, 2, 0), *b = run(NULL, 1024, 0, 2, 1);
    assert_same_bits(a, b);
    gb_chain_result_destroy(a);
    gb_chain_result_destroy(b);
    gb_recording_destroy(rec);
    (void)state;
}

static void test_nan_named_on_two_threads(void **state)
{
    const gb_recording *rec = *state;
    gb_recording *bad = gb_recording_create();
    assert_non_null(bad);
    for (size_t i = 0; i < gb_recording_count(rec); i++) {
        gb_channel ch;
        assert_int_equal(gb_recording_channel(rec, i, &ch), GB_OK);
        assert_int_equal(gb_recording_add(bad, ch.name, ch.unit, ch.sample_rate, ch.data, ch.length), GB_OK);
        if (ch.ppr > 0)
            assert_int_equal(gb_recording_set_ppr(bad, i, ch.ppr), GB_OK);
    }
    gb_channel ch;
    assert_int_equal(gb_recording_get(bad, "acc3", &ch), GB_OK);
    ((double *)ch.data)[ch.length / 2] = NAN;
    for (int jobs = 1; jobs <= 2; jobs++) {
        gb_chain_options opt;
        gb_chain_options_init(&opt);
        opt.tach = "tach_worm";
        opt.samples_per_rev = 256;
        opt.jobs = jobs;
        assert_null(gb_chain_run(bad, &opt));
        assert_int_equal(gb_error_code(), GB_EDATA);
        assert_non_null(strstr(gb_error_message(), "channel 'acc3'"));
    }
    gb_recording_destroy(bad);
}

static void test_negative_jobs_refused(void **state)
{
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    assert_int_equal(opt.jobs, 0);
    opt.tach = "tach_worm";
    opt.jobs = -1;
    assert_null(gb_chain_run(*state, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "jobs"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threads_same_bits),
        cmocka_unit_test(test_file_equals_memory_two_threads),
        cmocka_unit_test(test_nan_named_on_two_threads),
        cmocka_unit_test(test_negative_jobs_refused),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
