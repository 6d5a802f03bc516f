/* gb_chain_run end to end (docs/tach.md, docs/angle.md): a recording built in memory, with a 25 ppr
 * tach synthesised by gb_pulse_synthesize under a fluctuating speed and
 * accelerometer channels made of known worm orders (one at another sample rate),
 * must give the first-order index within 0.3 % (the target), the other
 * orders and the mean speed; and every bad input must fail with its code. */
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

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0
#define DUR 6.0
#define F0 20.0    /* rev/s: 1200 rpm */
#define EPS 0.03   /* speed fluctuation */
#define FF 1.3     /* Hz */

static double theta_true(double t)
{
    return 2.0 * M_PI * F0 * (t + EPS / (2.0 * M_PI * FF) * sin(2.0 * M_PI * FF * t));
}

static const int KO[] = { 1, 2, 3, 30 };
static const double KA[] = { 1.0, 0.4, 0.25, 0.1 }, KPHI[] = { 0.5, -1.2, 2.2, 0.1 };

static double signal_at(double t)
{
    double th = theta_true(t), v = 0.0;
    for (int k = 0; k < 4; k++)
        v += KA[k] * cos(KO[k] * th + KPHI[k]);
    return v;
}

/* tach_worm (25 ppr, ppr attribute set), tach_gear (215 ppr pulse channel), acc
 * (25.6 kHz, with a 50 Hz line and noise) and acc_slow (12.8 kHz, clean). */
static gb_recording *make_recording(int set_ppr)
{
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    const size_t n = (size_t)(DUR * FS);
    gb_test_add_tachs(rec, theta_true, n, FS, set_ppr);
    double *x = malloc(n * sizeof *x);
    assert_non_null(x);
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 3);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS;
        x[i] = signal_at(t) + 0.2 * cos(2.0 * M_PI * 50.0 * t) + 0.05 * gb_test_rng_normal(&rng);
    }
    assert_int_equal(gb_recording_add(rec, "acc", "m/s2", FS, x, n), GB_OK);
    for (size_t i = 0; i < n / 2; i++)
        x[i] = signal_at(2.0 * (double)i / FS);
    assert_int_equal(gb_recording_add(rec, "acc_slow", "m/s2", FS / 2.0, x, n / 2), GB_OK);
    free(x);
    return rec;
}

static int setup(void **state)
{
    *state = make_recording(1);
    return *state == NULL;
}

static int teardown(void **state)
{
    gb_recording_destroy(*state);
    return 0;
}

static void index_within_target(void **state)
{
    gb_recording *rec = *state;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    assert_int_equal(opt.samples_per_rev, 1024);
    assert_int_equal(opt.mesh_order, 1);
    opt.tach = "tach_worm";
    gb_chain_result *res = gb_chain_run(rec, &opt);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    /* default selection: the two accelerometers, not the pulse channels */
    assert_int_equal(res->n_channels, 2);
    assert_string_equal(res->channels[0].name, "acc");
    assert_string_equal(res->channels[1].name, "acc_slow");
    assert_int_equal(res->samples_per_rev, 1024);
    assert_true(res->revolutions >= 110 && res->revolutions <= 120);
    assert_non_null(res->t_query);
    assert_null(res->channels[0].angle);
    /* mean speed over the analysed revolutions: 1200 rpm within the fluctuation's
     * residue over a non-integer number of its periods */
    assert_close(res->mean_rpm, 1200.0, 0, 0.005);
    for (size_t c = 0; c < 2; c++) {
        const gb_chain_channel *ch = &res->channels[c];
        printf("%s: index %.6f (true %.3f)", ch->name, ch->index, KA[0]);
        for (int k = 1; k < 4; k++)
            printf(", order %d %.6f (%.3f)", KO[k], ch->orders[KO[k]], KA[k]);
        printf("\n");
        assert_close(ch->index, KA[0], 0, 3e-3);
        assert_close(ch->index, ch->orders[1], 0, 0);
        for (int k = 1; k < 4; k++)
            assert_close(ch->orders[KO[k]], KA[k], 0, 5e-3);
    }
    gb_chain_result_destroy(res);
}

/* Explicit channels, mesh order, S and keep_angle_signals: the angle-domain signal
 * is the TSA repeated (up to the noise and the non-synchronous line). */
static void options_are_honoured(void **state)
{
    gb_recording *rec = *state;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    const char *chans[] = { "acc_slow" };
    opt.channels = chans;
    opt.n_channels = 1;
    opt.samples_per_rev = 256;
    opt.mesh_order = 3;
    opt.keep_angle_signals = 1;
    opt.tach_opt.ppr = 25;
    gb_chain_result *res = gb_chain_run(rec, &opt);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(res->n_channels, 1);
    assert_int_equal(res->mesh_order, 3);
    const gb_chain_channel *ch = &res->channels[0];
    assert_close(ch->index, KA[2], 0, 5e-3);
    assert_non_null(ch->angle);
    for (size_t r = 0; r < res->revolutions; r += 7)
        for (size_t j = 0; j < 256; j += 13)
            assert_close(ch->angle[r * 256 + j], ch->tsa[j], 2e-3, 0);
    gb_chain_result_destroy(res);
}

static void bad_inputs_fail_with_their_code(void **state)
{
    gb_recording *rec = *state;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    assert_null(gb_chain_run(rec, &opt)); /* no tach named */
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.tach = "tach_nope";
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_ENOTFOUND);
    opt.tach = "tach_worm";
    const char *unknown[] = { "acc", "acc_q" };
    opt.channels = unknown;
    opt.n_channels = 2;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_ENOTFOUND);
    assert_non_null(strstr(gb_error_message(), "acc_q"));
    const char *twice[] = { "acc", "acc" };
    opt.channels = twice;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.channels = NULL;
    opt.n_channels = 0;
    opt.samples_per_rev = 1023;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.samples_per_rev = 2;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.samples_per_rev = 64;
    opt.mesh_order = 32;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.mesh_order = 0;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_chain_run(NULL, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_chain_result_destroy(NULL);
}

static void tach_without_ppr_is_refused(void **state)
{
    (void)state;
    gb_recording *rec = make_recording(0);
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "tach_worm"));
    assert_non_null(strstr(gb_error_message(), "ppr"));
    gb_recording_destroy(rec);
}

static void nan_in_a_channel_is_named(void **state)
{
    (void)state;
    gb_recording *rec = make_recording(1);
    gb_channel ch;
    assert_int_equal(gb_recording_get(rec, "acc_slow", &ch), GB_OK);
    double *x = malloc(ch.length * sizeof *x);
    assert_non_null(x);
    memcpy(x, ch.data, ch.length * sizeof *x);
    x[1234] = NAN;
    assert_int_equal(gb_recording_remove(rec, (size_t)gb_recording_find(rec, "acc_slow")), GB_OK);
    assert_int_equal(gb_recording_add_owned(rec, "acc_bad", "m/s2", FS / 2.0, x, ch.length), GB_OK);
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "acc_bad"));
    assert_non_null(strstr(gb_error_message(), "1234"));
    /* the other channel alone still works */
    const char *good[] = { "acc" };
    opt.channels = good;
    opt.n_channels = 1;
    gb_chain_result *res = gb_chain_run(rec, &opt);
    assert_non_null(res);
    gb_chain_result_destroy(res);
    gb_recording_destroy(rec);
}

/* The analysed revolutions as the result states them: whole revolutions from a stripe-0
 * edge to the stripe-0 edge R revolutions later, the range of the speed over one
 * revolution within them (1200 rpm with a 3 % fluctuation of 1.3 Hz), the
 * speed-variation limit, an edge list in memory giving the
 * pulse train's result to the bit, and a span. */
static void analysed_span_and_speed_range(void **state)
{
    gb_recording *rec = *state;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    opt.samples_per_rev = 256;
    gb_chain_result *res = gb_chain_run(rec, &opt);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    const double *T = gb_tach_edge_times(res->tach);
    size_t ne = gb_tach_edge_count(res->tach), k0 = 0;
    while (k0 < ne && T[k0] != res->first_edge_s)
        k0++;
    assert_true(k0 < ne && k0 + 25 * res->revolutions < ne);
    assert_true(T[k0 + 25 * res->revolutions] == res->last_edge_s);
    assert_close(res->mean_rpm, 60.0 * (double)res->revolutions / (res->last_edge_s - res->first_edge_s),
                 0, 1e-15);
    /* the speed over one revolution is the fluctuation averaged over that revolution's
     * duration D: amplitude EPS sin(x)/x with x = pi FF D, and D = T / (1 +- EPS sin(x)/x)
     * itself (T = 50 ms), solved by iteration; the window steps edge by edge (2 ms),
     * which samples the extremes to 1e-6 of the speed */
    double lo = 1.0, hi = 1.0;
    for (int it = 0; it < 20; it++) {
        const double xl = M_PI * FF / F0 * lo, xh = M_PI * FF / F0 * hi;
        lo = 1.0 / (1.0 - EPS * sin(xl) / xl);
        hi = 1.0 / (1.0 + EPS * sin(xh) / xh);
    }
    assert_close(res->min_rpm, 1200.0 / lo, 0, 2e-6);
    assert_close(res->max_rpm, 1200.0 / hi, 0, 2e-6);
    /* the grid starts on the first edge */
    assert_close(res->t_query[0], res->first_edge_s, 1e-12, 0);

    /* the same tach as an edge list: the same chain, to the bit */
    gb_recording *ed = gb_recording_create();
    const char *names[] = { "acc", "acc_slow" };
    for (int i = 0; i < 2; i++) {
        gb_channel ch;
        assert_int_equal(gb_recording_get(rec, names[i], &ch), GB_OK);
        assert_int_equal(gb_recording_add(ed, ch.name, ch.unit, ch.sample_rate, ch.data, ch.length), GB_OK);
    }
    assert_int_equal(gb_recording_add(ed, "edges", "s", 1.0, T, ne), GB_OK);
    gb_chain_options eo = opt;
    eo.tach = "edges";
    eo.tach_source = GB_TACH_EDGES;
    eo.tach_opt.ppr = 25;
    gb_chain_result *er = gb_chain_run(ed, &eo);
    if (er == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(er->revolutions, res->revolutions);
    assert_memory_equal(er->t_query, res->t_query, res->revolutions * 256 * sizeof(double));
    for (size_t c = 0; c < 2; c++)
        assert_memory_equal(er->channels[c].tsa, res->channels[c].tsa, 256 * sizeof(double));
    gb_chain_result_destroy(er);
    gb_recording_destroy(ed);

    /* a limit below the fluctuation's 6 % refuses the TSA, naming the range */
    opt.max_speed_variation = 0.05;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    char want[96];
    snprintf(want, sizeof want, "the speed varies from %.6g to %.6g rpm", res->min_rpm, res->max_rpm);
    assert_non_null(strstr(gb_error_message(), want));
    assert_non_null(strstr(gb_error_message(), "the limit is 5 %"));
    opt.max_speed_variation = INFINITY;
    gb_chain_result *again = gb_chain_run(rec, &opt);
    assert_non_null(again);
    assert_memory_equal(again->channels[0].tsa, res->channels[0].tsa, 256 * sizeof(double));
    gb_chain_result_destroy(again);

    /* a span: its revolutions only, a subset of the whole record's edges */
    opt.from_s = 2.0;
    opt.to_s = 4.5;
    gb_chain_result *part = gb_chain_run(rec, &opt);
    if (part == NULL)
        fail_msg("%s", gb_error_message());
    assert_true(part->first_edge_s >= 2.0 && part->first_edge_s < 2.0 + 0.05);
    assert_true(part->last_edge_s <= 4.5 && part->last_edge_s > 4.5 - 0.05);
    assert_int_equal(part->revolutions, (size_t)floor((part->last_edge_s - part->first_edge_s) * F0 + 0.5));
    assert_close(part->channels[1].index, KA[0], 0, 1e-5);
    gb_chain_result_destroy(part);
    gb_chain_result_destroy(res);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(index_within_target),
        cmocka_unit_test(options_are_honoured),
        cmocka_unit_test(bad_inputs_fail_with_their_code),
        cmocka_unit_test(tach_without_ppr_is_refused),
        cmocka_unit_test(nan_in_a_channel_is_named),
        cmocka_unit_test(analysed_span_and_speed_range),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
