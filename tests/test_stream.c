/* Bounded memory (docs/io.md "Memory"): the pulse synthesis fed theta a block at a time
 * gives gb_pulse_synthesize's samples to the bit, whatever the blocks (sizes that divide
 * nothing, one sample at a time); the streamed edge detector gives gb_edges_detect's
 * edges to the bit through a windowed source; the appending HDF5 writer gives what the
 * whole writer gives; and the simulation delivered in blocks (sizes that do not divide
 * the length) is the whole simulation's recording, every channel and every meta item. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"

#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"
#include "../src/dsp/tach_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const double FS = 25600.0;

/* a shaft at 1200 rpm with a 3 % speed ripple at 7 Hz (or from rest: t^2) */
static double *make_theta(size_t n, int from_rest)
{
    double *th = malloc(n * sizeof *th);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        th[i] = from_rest ? 2000.0 * t * t
                          : 2.0 * M_PI * 20.0 * (t + 0.03 / (2.0 * M_PI * 7.0) * (1.0 - cos(2.0 * M_PI * 7.0 * t)));
    }
    return th;
}

/* out[n] by the stream, theta pushed in blocks of `block` (reading after each) */
static int stream_synth(const double *th, size_t n_theta, size_t n, const gb_pulse_synth_options *o,
                        size_t block, size_t read_max, double *out)
{
    gb_pulse_stream *s = gb_pulse_stream_create(n_theta, FS, n, o);
    if (s == NULL)
        return gb_error_code();
    size_t got = 0;
    for (size_t i = 0; i < n_theta; i += block) {
        size_t m = n_theta - i < block ? n_theta - i : block;
        int rc = gb_pulse_stream_push(s, th + i, m);
        if (rc != GB_OK) {
            gb_pulse_stream_destroy(s);
            return rc;
        }
        size_t r;
        while ((r = gb_pulse_stream_read(s, out + got, read_max)) > 0)
            got += r;
    }
    gb_pulse_stream_destroy(s);
    return got == n ? GB_OK : GB_EDATA;
}

static void check_same(const double *th, size_t n_theta, size_t n, const gb_pulse_synth_options *o)
{
    double *whole = malloc(n * sizeof *whole), *part = malloc(n * sizeof *part);
    assert_int_equal(gb_pulse_synthesize(th, n_theta, FS, whole, n, FS, o, NULL, NULL), GB_OK);
    static const size_t blocks[] = { 1, 7, 999, 4097, 1 << 20 };
    static const size_t reads[] = { 3, 1 << 20, 1000, 5, 1 << 20 };
    for (size_t b = 0; b < sizeof blocks / sizeof *blocks; b++) {
        memset(part, 0, n * sizeof *part);
        assert_int_equal(stream_synth(th, n_theta, n, o, blocks[b], reads[b], part), GB_OK);
        assert_memory_equal(whole, part, n * sizeof *part);
    }
    free(whole);
    free(part);
}

static void test_pulse_stream_bits(void **state)
{
    (void)state;
    const size_t n = 51203, n_theta = n + 64;
    double *th = make_theta(n_theta, 0);
    gb_pulse_synth_options o;
    gb_pulse_synth_options_init(&o, 25);
    check_same(th, n_theta, n, &o);
    gb_pulse_synth_options_init(&o, 1);   /* edges 640 samples apart: the window grows */
    o.duty = 0.3;
    o.phase = 1.1;
    check_same(th, n_theta, n, &o);
    const double stripes[5] = { 0.0, 1.3, 2.5, 3.9, 5.0 };   /* an uneven tape */
    gb_pulse_synth_options_init(&o, 5);
    o.stripe_angles = stripes;
    o.bandwidth = 0.6;
    o.low = -2.0;
    o.high = 3.0;
    check_same(th, n_theta, n, &o);
    gb_pulse_synth_options_init(&o, 360);   /* edges 3.5 samples apart */
    check_same(th, n_theta, n, &o);
    /* no margin past the output: the last edges by the end slope */
    gb_pulse_synth_options_init(&o, 25);
    check_same(th, n, n, &o);
    free(th);
}

/* a shaft at rest at sample 0: the whole synthesis extends with the mean speed, which
 * the stream knows at the end only (it holds theta until then) */
static void test_pulse_stream_from_rest(void **state)
{
    (void)state;
    const size_t n = 20001, n_theta = n + 64;
    double *th = make_theta(n_theta, 1);
    gb_pulse_synth_options o;
    gb_pulse_synth_options_init(&o, 10);
    check_same(th, n_theta, n, &o);
    free(th);
}

static void test_pulse_stream_errors(void **state)
{
    (void)state;
    const size_t n = 1000;
    double *th = make_theta(n, 0), out[1000];
    gb_pulse_synth_options o;
    gb_pulse_synth_options_init(&o, 25);
    th[500] = th[499] - 1e-3;
    assert_int_equal(stream_synth(th, n, n, &o, 77, 1000, out), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "angle decreases at sample 500"));
    th[500] = NAN;
    assert_int_equal(stream_synth(th, n, n, &o, 77, 1000, out), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "angle is not finite at sample 500"));
    assert_null(gb_pulse_stream_create(n - 1, FS, n, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_pulse_stream *s = gb_pulse_stream_create(10, FS, 10, &o);
    assert_non_null(s);
    assert_int_equal(gb_pulse_stream_push(s, th, 11), GB_EINVAL);
    gb_pulse_stream_destroy(s);
    free(th);
}

/* ---- edges through a windowed source ---- */

typedef struct win {
    const double *x;
    double buf[70000];
    size_t calls;
} win;

/* a copy of x[a, b), as a file's window would hand it (never the array itself) */
static const double *win_read(void *ctx, size_t a, size_t b)
{
    win *w = ctx;
    assert_true(b - a <= sizeof w->buf / sizeof *w->buf);
    memcpy(w->buf, w->x + a, (b - a) * sizeof *w->buf);
    w->calls++;
    return w->buf;
}

static void check_edges(const double *x, size_t n, size_t i0, size_t len, const gb_edge_options *eo)
{
    double *t1 = NULL, *t2 = NULL;
    size_t n1 = 0, n2 = 0;
    assert_int_equal(gb_edges_detect(x + i0, len, FS, eo, &t1, &n1), GB_OK);
    static win w;
    w.x = x;
    w.calls = 0;
    gb_sample_source src = { .length = n, .window = win_read, .ctx = &w };
    int whole = 1;
    assert_int_equal(gb_edges_detect_source(&src, i0, len, FS, eo, &t2, &n2, &whole), GB_OK);
    assert_int_equal(whole, 0);
    assert_true(w.calls > 4);
    assert_int_equal(n1, n2);
    assert_memory_equal(t1, t2, n1 * sizeof *t1);
    free(t1);
    free(t2);
}

static void test_edges_source_bits(void **state)
{
    (void)state;
    const size_t n = 300007;
    double *th = make_theta(n + 64, 0), *x = malloc(n * sizeof *x);
    gb_pulse_synth_options o;
    gb_pulse_synth_options_init(&o, 25);
    assert_int_equal(gb_pulse_synthesize(th, n + 64, FS, x, n, FS, &o, NULL, NULL), GB_OK);
    unsigned seed = 7;
    for (size_t i = 0; i < n; i++) {   /* noise: the level windows' medians matter */
        seed = seed * 1103515245u + 12345u;
        x[i] += 0.05 * ((double)(seed >> 8) / (double)(1u << 24) - 0.5);
    }
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    check_edges(x, n, 0, n, &eo);
    check_edges(x, n, 12345, 200001, &eo);
    eo.polarity = GB_EDGE_FALLING;
    check_edges(x, n, 0, n, &eo);
    gb_edge_options_init(&eo);
    eo.method = GB_EDGE_LINEAR;
    eo.threshold = 2.0;
    check_edges(x, n, 0, n, &eo);
    /* AC coupling (levels that drift): the source says the channel is needed whole */
    double *ac = malloc(n * sizeof *ac), lvl = 0.0;
    for (size_t i = 0; i < n; i++) {
        lvl += (x[i] - lvl) / 3.0;
        ac[i] = x[i] - lvl;
    }
    gb_edge_options_init(&eo);
    static win w;
    w.x = ac;
    gb_sample_source src = { .length = n, .window = win_read, .ctx = &w };
    double *t = NULL;
    size_t cnt = 0;
    int whole = 0;
    assert_int_equal(gb_edges_detect_source(&src, 0, n, FS, &eo, &t, &cnt, &whole), GB_OK);
    assert_int_equal(whole, 1);
    assert_null(t);
    /* a NaN: the whole detector's message and index */
    x[200000] = NAN;
    w.x = x;
    assert_int_equal(gb_edges_detect_source(&src, 0, n, FS, &eo, &t, &cnt, &whole), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "not finite at sample 200000"));
    free(ac);
    free(x);
    free(th);
}

/* ---- the chain and the tach straight from files, the tach streamed ---- */

static void test_chain_file_streamed(void **state)
{
    (void)state;
    const size_t n = 400000;
    double *th = make_theta(n + 64, 0), *tach = malloc(n * sizeof *tach);
    double *acc = malloc(n * sizeof *acc), *acc2 = malloc(n * sizeof *acc2);
    gb_pulse_synth_options o;
    gb_pulse_synth_options_init(&o, 25);
    assert_int_equal(gb_pulse_synthesize(th, n + 64, FS, tach, n, FS, &o, NULL, NULL), GB_OK);
    for (size_t i = 0; i < n; i++) {
        acc[i] = sin(th[i]) + 0.3 * sin(7.0 * th[i] + 0.2);
        acc2[i] = cos(3.0 * th[i]);
    }
    gb_recording *rec = gb_recording_create();
    assert_int_equal(gb_recording_add(rec, "tach", "V", FS, tach, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 0, 25), GB_OK);
    assert_int_equal(gb_recording_add(rec, "acc", "m/s^2", FS, acc, n), GB_OK);
    assert_int_equal(gb_recording_add(rec, "acc2", "m/s^2", FS, acc2, n), GB_OK);
    char dir[] = "/tmp/gb_stream_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char h5[128], wav[128], side[140];
    snprintf(h5, sizeof h5, "%s/r.h5", dir);
    snprintf(wav, sizeof wav, "%s/r.wav", dir);
    snprintf(side, sizeof side, "%s.channels", wav);
    assert_int_equal(gb_recording_write(rec, h5, NULL), GB_OK);
    assert_int_equal(gb_recording_write(rec, wav, NULL), GB_OK);
    gb_tach_stream_min_set(0);   /* every pulse channel a window at a time */
    gb_chain_options co;
    gb_chain_options_init(&co);
    co.tach = "tach";
    co.samples_per_rev = 256;
    gb_chain_result *whole = gb_chain_run(rec, &co);
    assert_non_null(whole);
    co.drop_time_grid = 1;
    const char *files[2] = { h5, wav };
    for (int f = 0; f < 2; f++) {
        for (int span = 0; span < 2; span++) {
            gb_chain_options c2 = co;
            gb_chain_options c1 = co;
            c1.drop_time_grid = 0;
            if (span) {
                c1.from_s = c2.from_s = 1.3;
                c1.to_s = c2.to_s = 11.0;
            }
            gb_chain_result *ref = span ? gb_chain_run(rec, &c1) : NULL;
            gb_chain_result *res = gb_chain_run_file(files[f], NULL, &c2);
            const gb_chain_result *want = span ? ref : whole;
            assert_non_null(res);
            assert_null(res->t_query);
            assert_int_equal(res->revolutions, want->revolutions);
            assert_int_equal(res->n_channels, want->n_channels);
            assert_true(res->first_edge_s == want->first_edge_s && res->last_edge_s == want->last_edge_s);
            for (size_t i = 0; i < res->n_channels; i++)
                assert_memory_equal(res->channels[i].tsa, want->channels[i].tsa, 256 * sizeof(double));
            gb_chain_result_destroy(res);
            gb_chain_result_destroy(ref);
        }
        /* the tach alone (ias, te) */
        gb_tach_options to;
        gb_tach_options_init(&to, 25);
        gb_tach *t1 = gb_tach_from_pulses(tach + 1000, n - 3000, FS, &to);
        gb_recording_file *rf = gb_recording_file_open(files[f], NULL);
        assert_non_null(rf);
        gb_tach *t2 = gb_tach_from_file_pulses(rf, 0, 1000, n - 3000, &to);
        assert_non_null(t1);
        assert_non_null(t2);
        assert_int_equal(gb_tach_edge_count(t1), gb_tach_edge_count(t2));
        assert_memory_equal(gb_tach_edge_times(t1), gb_tach_edge_times(t2),
                            gb_tach_edge_count(t1) * sizeof(double));
        assert_null(gb_tach_from_file_pulses(rf, 0, 1000, n, &to));
        assert_int_equal(gb_error_code(), GB_EINVAL);
        gb_tach_destroy(t1);
        gb_tach_destroy(t2);
        gb_recording_file_close(rf);
    }
    gb_tach_stream_min_set(GB_TACH_STREAM_MIN);
    gb_chain_result_destroy(whole);
    gb_recording_destroy(rec);
    unlink(h5);
    unlink(wav);
    unlink(side);
    rmdir(dir);
    free(th);
    free(tach);
    free(acc);
    free(acc2);
}

/* ---- the appending writer against the whole writer ---- */

static void test_writer_matches_whole(void **state)
{
    (void)state;
    char dir[] = "/tmp/gb_stream_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char whole[128], part[128];
    snprintf(whole, sizeof whole, "%s/whole.h5", dir);
    snprintf(part, sizeof part, "%s/part.h5", dir);
    const size_t na = 200003, nb = 1000;   /* > one chunk, not a multiple; < one chunk */
    double *a = malloc(na * sizeof *a), b[1000];
    for (size_t i = 0; i < na; i++)
        a[i] = sin(0.001 * (double)i) * 3.0 + (double)(i % 17);
    for (size_t i = 0; i < nb; i++)
        b[i] = -(double)i / 7.0;
    gb_recording *rec = gb_recording_create();
    assert_int_equal(gb_recording_add(rec, "acc", "m/s^2", 25600.0, a, na), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach", "V", 1000.0, b, nb), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 1, 25), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "speed_rpm", 1200.0), GB_OK);
    assert_int_equal(gb_recording_set_meta_string(rec, "rig", "worm"), GB_OK);
    for (int f32 = 0; f32 <= 1; f32++) {
        gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = f32, .deflate_level = f32 ? 0 : 4 };
        assert_int_equal(gb_recording_write(rec, whole, &wo), GB_OK);
        gb_recording_writer *w = gb_recording_writer_create(part, &wo);
        assert_non_null(w);
        assert_int_equal(gb_recording_writer_add(w, "acc", "m/s^2", 25600.0, 0, na), GB_OK);
        assert_int_equal(gb_recording_writer_add(w, "tach", "V", 1000.0, 25, nb), GB_OK);
        /* interleaved blocks of sizes that divide nothing */
        size_t ia = 0, ib = 0;
        while (ia < na || ib < nb) {
            size_t ma = na - ia < 7919 ? na - ia : 7919, mb = nb - ib < 13 ? nb - ib : 13;
            if (ma > 0)
                assert_int_equal(gb_recording_writer_append(w, 0, a + ia, ma), GB_OK);
            if (mb > 0)
                assert_int_equal(gb_recording_writer_append(w, 1, b + ib, mb), GB_OK);
            ia += ma;
            ib += mb;
        }
        assert_int_equal(gb_recording_writer_append(w, 1, b, 1), GB_EINVAL);
        assert_int_equal(gb_recording_writer_finish(w, rec), GB_OK);
        gb_recording *r1 = gb_recording_read(whole, NULL), *r2 = gb_recording_read(part, NULL);
        assert_non_null(r1);
        assert_non_null(r2);
        assert_int_equal(gb_recording_count(r2), 2);
        for (size_t i = 0; i < 2; i++) {
            gb_channel c1, c2;
            gb_recording_channel(r1, i, &c1);
            gb_recording_channel(r2, i, &c2);
            assert_string_equal(c1.name, c2.name);
            assert_string_equal(c1.unit, c2.unit);
            assert_int_equal(c1.ppr, c2.ppr);
            assert_true(c1.sample_rate == c2.sample_rate);
            assert_int_equal(c1.length, c2.length);
            assert_memory_equal(c1.data, c2.data, c1.length * sizeof *c1.data);
        }
        assert_int_equal(gb_recording_meta_count(r2), 2);
        const char *rig;
        assert_int_equal(gb_recording_get_meta_string(r2, "rig", &rig), GB_OK);
        assert_string_equal(rig, "worm");
        gb_recording_destroy(r1);
        gb_recording_destroy(r2);
    }
    /* a channel short of its samples: refused, nothing left behind */
    unlink(part);
    gb_recording_writer *w = gb_recording_writer_create(part, NULL);
    assert_int_equal(gb_recording_writer_add(w, "acc", "", 100.0, 0, 10), GB_OK);
    assert_int_equal(gb_recording_writer_append(w, 0, b, 9), GB_OK);
    assert_int_equal(gb_recording_writer_add(w, "late", "", 100.0, 0, 10), GB_EINVAL);
    assert_int_equal(gb_recording_writer_finish(w, NULL), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "channel 'acc' got 9 of its 10 samples"));
    assert_int_equal(access(part, F_OK), -1);
    /* (MAT v5, TDMS and UFF58 stream too: tests/test_recording_checksum.c, row_writers) */
    unlink(whole);
    rmdir(dir);
    gb_recording_destroy(rec);
    free(a);
}

/* ---- the simulation in blocks ---- */

typedef struct collect {
    size_t n_channels, length;
    double **x;
    size_t at;
} collect;

static int collect_begin(const gb_sim_layout *l, void *user)
{
    collect *c = user;
    c->n_channels = l->n_channels;
    c->length = l->length;
    c->x = calloc(l->n_channels, sizeof *c->x);
    for (size_t i = 0; i < l->n_channels; i++)
        c->x[i] = malloc(l->length * sizeof **c->x);
    return 0;
}

static int collect_block(size_t first, size_t n, const double *const *x, void *user)
{
    collect *c = user;
    assert_int_equal(first, c->at);
    for (size_t i = 0; i < c->n_channels; i++)
        memcpy(c->x[i] + first, x[i], n * sizeof *x[i]);
    c->at += n;
    return 0;
}

static void test_simulate_blocks(void **state)
{
    (void)state;
    gb_params p;
    gb_params_init(&p);
    snprintf(p.mesh_surface, sizeof p.mesh_surface, "%s", gb_test_harmonic_surface_path());
    p.duration_s = 0.2;
    p.settle_s = 0.05;
    gb_recording *whole = NULL;
    int wrc = gb_simulate(&p, &whole, NULL, NULL);
    if (wrc != GB_OK)
        print_message("%s\n", gb_error_message());
    assert_int_equal(wrc, GB_OK);
    static const size_t blocks[] = { 4097, 1000, 1 };
    for (size_t b = 0; b < sizeof blocks / sizeof *blocks; b++) {
        collect c = { 0 };
        gb_sim_sink sink = { .begin = collect_begin, .block = collect_block, .user = &c,
                             .block_samples = blocks[b] };
        gb_recording *meta = NULL;
        int rc = gb_simulate_sink(&p, &sink, &meta, NULL, NULL);
        if (rc != GB_OK)
            print_message("%s\n", gb_error_message());
        assert_int_equal(rc, GB_OK);
        assert_int_equal(c.at, c.length);
        assert_int_equal(c.n_channels, gb_recording_count(whole));
        for (size_t i = 0; i < c.n_channels; i++) {
            gb_channel ch;
            gb_recording_channel(whole, i, &ch);
            assert_int_equal(ch.length, c.length);
            assert_memory_equal(ch.data, c.x[i], ch.length * sizeof *ch.data);
            free(c.x[i]);
        }
        free(c.x);
        assert_int_equal(gb_recording_meta_count(meta), gb_recording_meta_count(whole));
        for (size_t k = 0; k < gb_recording_meta_count(whole); k++) {
            int num;
            const char *key = gb_recording_meta_key(whole, k, &num);
            assert_string_equal(key, gb_recording_meta_key(meta, k, NULL));
            if (num) {
                double v1, v2;
                gb_recording_get_meta_number(whole, key, &v1);
                gb_recording_get_meta_number(meta, key, &v2);
                assert_memory_equal(&v1, &v2, sizeof v1);
            }
        }
        gb_recording_destroy(meta);
    }
    gb_recording_destroy(whole);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pulse_stream_bits),
        cmocka_unit_test(test_pulse_stream_from_rest),
        cmocka_unit_test(test_pulse_stream_errors),
        cmocka_unit_test(test_edges_source_bits),
        cmocka_unit_test(test_chain_file_streamed),
        cmocka_unit_test(test_writer_matches_whole),
        cmocka_unit_test(test_simulate_blocks),
    };
    return cmocka_run_group_tests(tests, gb_test_harmonic_surface_setup, gb_test_harmonic_surface_teardown);
}
