/* The chain over changing speed and over part of a recording (docs/angle.md): a
 * 500 -> 3000 rpm run-up in 4 s (a 6:1 speed range) with a once-per-revolution tach
 * synthesised by gb_pulse_synthesize, and one channel per S in {32, ..., 1024} made of
 * known orders up to S/2 - 1, x(t) = sum A_k cos(k theta(t) + phi_k), plus two orders
 * above S/2 that would fold onto orders below it if the anti-aliasing were not done in
 * orders. Every order below S/2 must come out of the resampled signal within the issue's
 * 0.5 % (and within what the resampler's interpolation and the edge timing leave); the
 * TSA over the run-up is refused, naming the speed range; the same holds at steady
 * speed (accepted there); --from/--to select revolutions that do not depend on S; edge
 * and angle reference channels give what the pulse train they came from gives. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 96000.0        /* Hz: 3000 rpm x 768 orders = 38.4 kHz stays below 0.45 fs */
#define DUR 4.0           /* s */
#define RPM0 500.0
#define RPM1 3000.0
#define RPM_STEADY 1750.0
#define PHASE0 0.3        /* rad: the shaft angle at t = 0; the tach's edges are at 2 pi k */
#define N_S 6

static const size_t SS[N_S] = { 32, 64, 128, 256, 512, 1024 };

/* the orders of channel acc_S<S>: six below S/2 (down to S/2 - 1), checked, and two
 * above it (S/2 + 1 folds onto S/2 - 1 and 3S/4 onto S/4 at S per revolution) that the
 * anti-alias filter must remove */
#define N_ORD 6
#define N_ABOVE 2
static void orders_of(size_t S, int *k, double *a, double *phi)
{
    const int ks[N_ORD + N_ABOVE] = { 1, 3, (int)S / 8 + 1, (int)S / 4 - 1, (int)S / 2 - 2,
                                      (int)S / 2 - 1, (int)S / 2 + 1, 3 * (int)S / 4 };
    for (int j = 0; j < N_ORD + N_ABOVE; j++) {
        k[j] = ks[j];
        a[j] = j < N_ORD ? 1.0 / (1.0 + 0.5 * j) : 0.5;
        phi[j] = 0.7 * j - 1.1;
    }
}

typedef double (*theta_fn)(double);

static double theta_runup(double t)
{
    const double f0 = RPM0 / 60.0, f1 = RPM1 / 60.0;
    return PHASE0 + 2.0 * M_PI * (f0 * t + 0.5 * (f1 - f0) / DUR * t * t);
}

static double theta_steady(double t)
{
    return PHASE0 + 2.0 * M_PI * RPM_STEADY / 60.0 * t;
}

/* tach (1 ppr pulses rising at theta = 2 pi k, the ppr attribute set), edges (the exact
 * rising-edge times of that pulse train), angle (theta(t) sampled at FS: its angle 0
 * mod 2 pi is a rising edge, as stripe 0 of the pulses) and acc_S<S> for every S */
static gb_recording *make_recording(theta_fn theta)
{
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    const size_t n = (size_t)(DUR * FS);
    const double theta_rate = 5000.0;
    const size_t nth = (size_t)(DUR * theta_rate) + 10;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    assert_non_null(th);
    assert_non_null(x);
    for (size_t k = 0; k < nth; k++)
        th[k] = theta((double)k / theta_rate);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 1);
    so.phase = 0.0;
    double *edges = NULL;
    size_t n_edges = 0;
    assert_int_equal(gb_pulse_synthesize(th, nth, theta_rate, x, n, FS, &so, &edges, &n_edges), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach", "V", FS, x, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, gb_recording_count(rec) - 1, 1), GB_OK);
    assert_int_equal(gb_recording_add(rec, "edges", "s", 1.0, edges, n_edges), GB_OK);
    free(edges);
    for (size_t i = 0; i < n; i++)
        x[i] = theta((double)i / FS);
    assert_int_equal(gb_recording_add(rec, "angle", "rad", FS, x, n), GB_OK);
    for (int s = 0; s < N_S; s++) {
        int k[N_ORD + N_ABOVE];
        double a[N_ORD + N_ABOVE], phi[N_ORD + N_ABOVE];
        orders_of(SS[s], k, a, phi);
        for (size_t i = 0; i < n; i++) {
            double t = (double)i / FS, v = 0.0, tt = theta(t);
            for (int j = 0; j < N_ORD + N_ABOVE; j++)
                v += a[j] * cos(k[j] * tt + phi[j]);
            x[i] = v;
        }
        char name[32];
        snprintf(name, sizeof name, "acc_S%zu", SS[s]);
        assert_int_equal(gb_recording_add(rec, name, "m/s2", FS, x, n), GB_OK);
    }
    free(th);
    free(x);
    return rec;
}

typedef struct fixture {
    gb_recording *runup, *steady;
} fixture;

static int setup(void **state)
{
    fixture *f = malloc(sizeof *f);
    if (f == NULL)
        return 1;
    f->runup = make_recording(theta_runup);
    f->steady = make_recording(theta_steady);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    gb_recording_destroy(f->runup);
    gb_recording_destroy(f->steady);
    free(f);
    return 0;
}

static void options_for(gb_chain_options *opt, size_t S, const char **chan)
{
    gb_chain_options_init(opt);
    opt->tach = "tach";
    opt->samples_per_rev = S;
    opt->channels = chan;
    opt->n_channels = 1;
    /* once per revolution, the first interval of the run-up is 1.39 times the median of
     * the next eight: a pulse check at its default tolerance (0.35) takes it for a fault */
    opt->tach_opt.tolerance = 0.45;
}

/* amplitude and phase of order k in y[R S] over its whole revolutions (a DFT of the
 * whole record at bin k R, independent of the library) */
static double order_of(const double *y, size_t R, size_t S, int k, double *phase)
{
    double re = 0.0, im = 0.0;
    for (size_t j = 0; j < R * S; j++) {
        double w = 2.0 * M_PI * (double)k * (double)(j % S) / (double)S;
        re += y[j] * cos(w);
        im -= y[j] * sin(w);
    }
    if (phase != NULL)
        *phase = atan2(im, re);
    return 2.0 * hypot(re, im) / (double)(R * S);
}

/* The physics' bound on an order's amplitude error here: the interpolation leaves
 * 2.3e-5 of the amplitude up to 0.45 fs (docs/angle.md) and the edge timing (1e-6 of
 * a sample rms) a phase error far below it; the sum of six orders and two removed ones
 * makes the bound apply to the largest amplitude (1): 5e-5 of it. */
#define ORDER_TOL 5e-5
/* the issue's target */
#define ISSUE_TOL 5e-3

/* every order of the set within the tolerances, the two above S/2 and every order not
 * in the set below 5e-5 of the unit amplitude: nothing folded */
static void check_orders(const gb_chain_result *res, size_t S, const char *what, int own_dft)
{
    int k[N_ORD + N_ABOVE];
    double a[N_ORD + N_ABOVE], phi[N_ORD + N_ABOVE];
    orders_of(S, k, a, phi);
    const gb_chain_channel *ch = &res->channels[0];
    double worst = 0.0;
    for (int j = 0; j < N_ORD; j++) {
        double got = own_dft ? order_of(ch->angle, res->revolutions, S, k[j], NULL) : ch->orders[k[j]];
        double err = fabs(got - a[j]);
        worst = fmax(worst, err / a[j]);
        if (!(err <= ORDER_TOL && err <= ISSUE_TOL * a[j]))
            fail_msg("%s, S = %zu: order %d is %.8f, not %.8f (error %.2e)", what, S, k[j], got, a[j],
                     err / a[j]);
    }
    double stray = 0.0;
    int at = 0;
    for (size_t o = 1; o < S / 2; o++) {
        int listed = 0;
        for (int j = 0; j < N_ORD; j++)
            listed |= (size_t)k[j] == o;
        if (!listed && ch->orders[o] > stray) {
            stray = ch->orders[o];
            at = (int)o;
        }
    }
    printf("%s, S = %4zu: %3zu revolutions, %.1f to %.1f rpm, worst order error %.1e, "
           "largest other order %.1e (order %d)\n", what, S, res->revolutions, res->min_rpm,
           res->max_rpm, worst, stray, at);
    assert_true(stray <= ORDER_TOL);
}

static void runup_orders_at_every_s(void **state)
{
    fixture *f = *state;
    for (int s = 0; s < N_S; s++) {
        char name[32];
        snprintf(name, sizeof name, "acc_S%zu", SS[s]);
        const char *chan[] = { name };
        gb_chain_options opt;
        options_for(&opt, SS[s], chan);
        opt.max_speed_variation = INFINITY;   /* what resample asks for */
        opt.keep_angle_signals = 1;
        gb_chain_result *res = gb_chain_run(f->runup, &opt);
        if (res == NULL)
            fail_msg("S = %zu: %s", SS[s], gb_error_message());
        assert_int_equal(res->samples_per_rev, SS[s]);
        assert_non_null(res->channels[0].angle);
        /* the IAS over the analysed revolutions spans the run-up: its first and last
         * revolutions' means */
        assert_true(res->min_rpm > RPM0 && res->min_rpm < RPM0 * 1.25);
        assert_true(res->max_rpm < RPM1 && res->max_rpm > RPM1 * 0.95);
        check_orders(res, SS[s], "run-up, resampled", 1);
        /* the TSA path (no angle signal kept) low-passes the TSA instead: the same
         * orders to rounding */
        opt.keep_angle_signals = 0;
        gb_chain_result *tsa = gb_chain_run(f->runup, &opt);
        assert_non_null(tsa);
        assert_int_equal(tsa->revolutions, res->revolutions);
        for (size_t o = 0; o < SS[s] / 2; o++)
            assert_close(tsa->channels[0].orders[o], res->channels[0].orders[o], 1e-12, 0);
        gb_chain_result_destroy(tsa);
        gb_chain_result_destroy(res);
    }
}

static void runup_tsa_is_refused_with_the_speed_range(void **state)
{
    fixture *f = *state;
    const char *chan[] = { "acc_S64" };
    gb_chain_options opt;
    options_for(&opt, 64, chan);
    opt.max_speed_variation = INFINITY;
    gb_chain_result *res = gb_chain_run(f->runup, &opt);
    assert_non_null(res);
    char want[160];
    snprintf(want, sizeof want, "the speed varies from %.6g to %.6g rpm (%.3g %% of the mean) over "
             "the analysed revolutions", res->min_rpm, res->max_rpm,
             100.0 * (res->max_rpm - res->min_rpm) / res->mean_rpm);
    gb_chain_result_destroy(res);
    options_for(&opt, 64, chan);
    assert_close(opt.max_speed_variation, 0.10, 0, 0);
    assert_null(gb_chain_run(f->runup, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    const char *msg = gb_error_message();
    printf("refused: %s\n", msg);
    assert_non_null(strstr(msg, want));
    assert_non_null(strstr(msg, "--from/--to"));
    assert_non_null(strstr(msg, "--max-speed-variation"));
    assert_non_null(strstr(msg, "the limit is 10 %"));
    /* a steady part of the run-up passes: 2.00 to 2.15 s is 1875 to 1969 rpm, 5 % */
    opt.from_s = 2.0;
    opt.to_s = 2.15;
    res = gb_chain_run(f->runup, &opt);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    assert_true((res->max_rpm - res->min_rpm) / res->mean_rpm < 0.06);
    check_orders(res, 64, "run-up, 2.00 to 2.15 s", 0);
    gb_chain_result_destroy(res);
    /* and a limit above the run-up's range lets it through */
    opt.from_s = 0.0;
    opt.to_s = INFINITY;
    opt.max_speed_variation = 2.0;
    res = gb_chain_run(f->runup, &opt);
    assert_non_null(res);
    gb_chain_result_destroy(res);
}

static void steady_orders_at_every_s(void **state)
{
    fixture *f = *state;
    for (int s = 0; s < N_S; s++) {
        char name[32];
        snprintf(name, sizeof name, "acc_S%zu", SS[s]);
        const char *chan[] = { name };
        gb_chain_options opt;
        options_for(&opt, SS[s], chan);   /* the default limit: accepted */
        gb_chain_result *res = gb_chain_run(f->steady, &opt);
        if (res == NULL)
            fail_msg("S = %zu: %s", SS[s], gb_error_message());
        assert_close(res->mean_rpm, RPM_STEADY, 0, 1e-7);
        check_orders(res, SS[s], "steady, TSA", 0);
        opt.keep_angle_signals = 1;
        gb_chain_result_destroy(res);
        res = gb_chain_run(f->steady, &opt);
        assert_non_null(res);
        check_orders(res, SS[s], "steady, resampled", 1);
        gb_chain_result_destroy(res);
    }
}

/* --from/--to: the revolutions are those whose edges lie in the span, the same at
 * every S; first/last edge and the IAS range are those of the true edges there. */
static void span_selects_the_same_revolutions_at_every_s(void **state)
{
    fixture *f = *state;
    gb_channel ed;
    assert_int_equal(gb_recording_get(f->runup, "edges", &ed), GB_OK);
    const double from = 1.0, to = 3.0;
    size_t a = 0, b = ed.length - 1;
    while (ed.data[a] < from)
        a++;
    while (ed.data[b] > to)
        b--;
    gb_chain_result *ref = NULL;
    for (int s = 0; s < N_S; s++) {
        char name[32];
        snprintf(name, sizeof name, "acc_S%zu", SS[s]);
        const char *chan[] = { name };
        gb_chain_options opt;
        options_for(&opt, SS[s], chan);
        opt.max_speed_variation = INFINITY;
        opt.from_s = from;
        opt.to_s = to;
        gb_chain_result *res = gb_chain_run(f->runup, &opt);
        if (res == NULL)
            fail_msg("S = %zu: %s", SS[s], gb_error_message());
        /* the true edges to the edge detector's accuracy (1e-6 of a sample rms, 1e-9 s
         * is 1e-4 sample) */
        assert_int_equal(res->revolutions, b - a);
        assert_close(res->first_edge_s, ed.data[a], 1e-9, 0);
        assert_close(res->last_edge_s, ed.data[b], 1e-9, 0);
        double rmin = INFINITY, rmax = 0.0;
        for (size_t i = a; i < b; i++) {
            double r = 60.0 / (ed.data[i + 1] - ed.data[i]);
            rmin = fmin(rmin, r);
            rmax = fmax(rmax, r);
        }
        assert_close(res->min_rpm, rmin, 0, 1e-8);
        assert_close(res->max_rpm, rmax, 0, 1e-8);
        assert_close(res->mean_rpm, 60.0 * (double)(b - a) / (ed.data[b] - ed.data[a]), 0, 1e-8);
        check_orders(res, SS[s], "run-up, 1 to 3 s", 0);
        if (ref == NULL) {
            ref = res;
            continue;
        }
        /* the same revolutions at every S, to the bit */
        assert_int_equal(res->revolutions, ref->revolutions);
        assert_true(res->first_edge_s == ref->first_edge_s);
        assert_true(res->last_edge_s == ref->last_edge_s);
        assert_true(res->min_rpm == ref->min_rpm && res->max_rpm == ref->max_rpm);
        assert_true(res->theta_start == ref->theta_start);
        gb_chain_result_destroy(res);
    }
    gb_chain_result_destroy(ref);
}

/* The edge list and the angle channel the pulse train came from give its revolutions
 * and its orders: the revolutions' edges to the detector's accuracy, the orders to the
 * tolerance of each (a phase error d theta of the reference costs an order k about
 * (k d theta)^2 / 2 of its amplitude: nothing at 1e-9 s). */
static void edge_and_angle_references_agree_with_the_pulses(void **state)
{
    fixture *f = *state;
    const gb_recording *recs[2] = { f->runup, f->steady };
    for (int r = 0; r < 2; r++) {
        const char *chan[] = { "acc_S256" };
        gb_chain_options opt;
        options_for(&opt, 256, chan);
        opt.max_speed_variation = INFINITY;
        opt.from_s = r == 0 ? 0.5 : 0.0;
        opt.to_s = r == 0 ? 3.5 : INFINITY;
        gb_chain_result *pulses = gb_chain_run(recs[r], &opt);
        if (pulses == NULL)
            fail_msg("%s", gb_error_message());
        opt.tach = "edges";
        opt.tach_source = GB_TACH_EDGES;
        opt.tach_opt.ppr = 1;
        gb_chain_result *edges = gb_chain_run(recs[r], &opt);
        if (edges == NULL)
            fail_msg("edges: %s", gb_error_message());
        opt.tach = "angle";
        opt.tach_source = GB_TACH_ANGLE;
        opt.tach_opt.ppr = 0;   /* 64 knots per revolution */
        gb_chain_result *angle = gb_chain_run(recs[r], &opt);
        if (angle == NULL)
            fail_msg("angle: %s", gb_error_message());
        /* the angle channel in encoder counts, 4096 per revolution */
        gb_channel ch;
        assert_int_equal(gb_recording_get(recs[r], "angle", &ch), GB_OK);
        gb_recording *counts = gb_recording_create();
        double *c = malloc(ch.length * sizeof *c);
        assert_non_null(c);
        for (size_t i = 0; i < ch.length; i++)
            c[i] = ch.data[i] * 4096.0 / (2.0 * M_PI);
        assert_int_equal(gb_recording_add_owned(counts, "enc", "counts", FS, c, ch.length), GB_OK);
        gb_channel acc;
        assert_int_equal(gb_recording_get(recs[r], "acc_S256", &acc), GB_OK);
        assert_int_equal(gb_recording_add(counts, "acc_S256", "m/s2", FS, acc.data, acc.length), GB_OK);
        opt.tach = "enc";
        opt.counts_per_rev = 4096.0;
        gb_chain_result *enc = gb_chain_run(counts, &opt);
        if (enc == NULL)
            fail_msg("encoder counts: %s", gb_error_message());
        const gb_chain_result *kinds[3] = { edges, angle, enc };
        for (int k = 0; k < 3; k++) {
            const gb_chain_result *o = kinds[k];
            assert_int_equal(o->revolutions, pulses->revolutions);
            assert_close(o->first_edge_s, pulses->first_edge_s, 1e-9, 0);
            assert_close(o->last_edge_s, pulses->last_edge_s, 1e-9, 0);
            for (size_t q = 1; q < 128; q++)
                assert_close(o->channels[0].orders[q], pulses->channels[0].orders[q], 2e-6, 0);
            assert_close(o->channels[0].index, pulses->channels[0].index, 2e-6, 0);
        }
        printf("%s: index pulses %.9f, edges %.9f, angle %.9f, counts %.9f\n",
               r == 0 ? "run-up 0.5 to 3.5 s" : "steady", pulses->channels[0].index,
               edges->channels[0].index, angle->channels[0].index, enc->channels[0].index);
        gb_chain_result_destroy(pulses);
        gb_chain_result_destroy(edges);
        gb_chain_result_destroy(angle);
        gb_chain_result_destroy(enc);
        gb_recording_destroy(counts);
    }
}

static void bad_spans_and_options_fail_with_their_code(void **state)
{
    fixture *f = *state;
    const char *chan[] = { "acc_S32" };
    gb_chain_options opt;
    options_for(&opt, 32, chan);
    opt.from_s = 2.0;
    opt.to_s = 2.0;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "from 2 s to 2 s"));
    opt.from_s = 5.0;
    opt.to_s = INFINITY;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "starts at 5 s, beyond the end of the recording (3.99999 s)"));
    opt.from_s = -1.0;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.from_s = NAN;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    /* 1750 rpm: a revolution takes 34 ms */
    opt.from_s = 1.0;
    opt.to_s = 1.03;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    printf("short span: %s\n", gb_error_message());
    assert_non_null(strstr(gb_error_message(), "tach channel 'tach' from 1 to 1.03 s: 1 edges do not "
                           "make one whole revolution"));
    /* a channel that ends before one whole revolution of the tach */
    gb_recording *cut = gb_recording_create();
    gb_channel tc, ac;
    assert_int_equal(gb_recording_get(f->steady, "tach", &tc), GB_OK);
    assert_int_equal(gb_recording_get(f->steady, "acc_S32", &ac), GB_OK);
    assert_int_equal(gb_recording_add(cut, "tach", "V", FS, tc.data, tc.length), GB_OK);
    assert_int_equal(gb_recording_set_ppr(cut, 0, 1), GB_OK);
    assert_int_equal(gb_recording_add(cut, "acc_S32", "m/s2", FS, ac.data, 6000), GB_OK);
    opt.from_s = 0.0;
    opt.to_s = INFINITY;
    assert_null(gb_chain_run(cut, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    printf("short channel: %s\n", gb_error_message());
    assert_non_null(strstr(gb_error_message(), "too short for one whole revolution of 'tach'"));
    opt.to_s = 0.2;
    assert_null(gb_chain_run(cut, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    printf("short channel, span: %s\n", gb_error_message());
    assert_non_null(strstr(gb_error_message(), "not one whole revolution of 'tach'"));
    gb_recording_destroy(cut);
    opt.tach = "edges";
    opt.tach_source = GB_TACH_EDGES;
    opt.tach_opt.ppr = 1;
    opt.from_s = 1.0;
    opt.to_s = 1.001;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "no edge time lies within 1 to 1.001 s"));
    gb_chain_options_init(&opt);
    options_for(&opt, 32, chan);
    opt.max_speed_variation = 0.0;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.max_speed_variation = NAN;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.max_speed_variation = 0.1;
    opt.tach_source = (gb_tach_source)7;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    opt.tach_source = GB_TACH_ANGLE;
    opt.tach = "angle";
    opt.counts_per_rev = -4.0;
    assert_null(gb_chain_run(f->steady, &opt));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    /* an edge list that goes back is bad data, named */
    gb_recording *rec = gb_recording_create();
    const double back[] = { 0.1, 0.2, 0.3, 0.25, 0.5, 0.6 };
    assert_int_equal(gb_recording_add(rec, "edges", "s", 1.0, back, 6), GB_OK);
    gb_chain_options_init(&opt);
    opt.tach = "edges";
    opt.tach_source = GB_TACH_EDGES;
    opt.tach_opt.ppr = 1;
    assert_null(gb_chain_run(rec, &opt));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "tach channel 'edges': edge times are not increasing"));
    gb_recording_destroy(rec);
}

/* ---- the streamed output (gb_chain_stream_run: what `resample` writes) --------------- */
typedef struct stream_capture {
    double *y, *t;
    size_t n, cap, begun;
} stream_capture;

static int cap_begin(void *ctx, const gb_chain_result *res)
{
    stream_capture *c = ctx;
    c->cap = res->revolutions * res->samples_per_rev;
    c->y = malloc(c->cap * sizeof *c->y);
    c->t = malloc(c->cap * sizeof *c->t);
    c->begun++;
    return c->y != NULL && c->t != NULL ? GB_OK : gb_error_set(GB_ENOMEM, "out of memory");
}

static int cap_samples(void *ctx, const size_t *chan, size_t k, const double *const *y,
                       const double *t, size_t n)
{
    stream_capture *c = ctx;
    if (k != 1 || chan[0] != 0 || t == NULL || c->n + n > c->cap)
        return gb_error_set(GB_EINVAL, "capture: %zu channels, %zu + %zu of %zu", k, c->n, n, c->cap);
    memcpy(c->y + c->n, y[0], n * sizeof *y[0]);
    memcpy(c->t + c->n, t, n * sizeof *t);
    c->n += n;
    return GB_OK;
}

/* The streamed signal (gb_order_filter: FIR flat to S/2 - 1, 160 dB from S/2, the ends
 * periodic) at every S over the 6:1 run-up: its orders, by an own DFT and from the
 * result's TSA, to the same bounds as the held signal's; nothing folded; its times the
 * held grid's to the bit; the signal itself within the interpolation's error of the
 * held one (both approximate the same band-limited signal). */
static void runup_streamed_at_every_s(void **state)
{
    fixture *f = *state;
    for (int s = 0; s < N_S; s++) {
        char name[32];
        snprintf(name, sizeof name, "acc_S%zu", SS[s]);
        const char *chan[] = { name };
        gb_chain_options opt;
        options_for(&opt, SS[s], chan);
        opt.max_speed_variation = INFINITY;
        opt.keep_angle_signals = 1;
        gb_chain_result *held = gb_chain_run(f->runup, &opt);
        assert_non_null(held);
        stream_capture cap = { 0 };
        gb_chain_stream st = { cap_begin, cap_samples, &cap };
        gb_chain_result *res = gb_chain_stream_run(f->runup, &opt, &st);
        if (res == NULL)
            fail_msg("S = %zu: %s", SS[s], gb_error_message());
        assert_int_equal(cap.begun, 1);
        assert_int_equal(res->revolutions, held->revolutions);
        assert_null(res->channels[0].angle);
        const size_t n = res->revolutions * SS[s];
        assert_int_equal(cap.n, n);
        assert_memory_equal(cap.t, held->t_query, n * sizeof *cap.t);
        double diff = 0.0;
        for (size_t j = 0; j < n; j++)
            diff = fmax(diff, fabs(cap.y[j] - held->channels[0].angle[j]));
        printf("run-up, streamed, S = %4zu: max |streamed - held| %.1e (amplitudes sum to 4.6)\n",
               SS[s], diff);
        assert_true(diff <= ORDER_TOL);
        check_orders(res, SS[s], "run-up, streamed TSA", 0);
        res->channels[0].angle = cap.y;   /* freed with the result */
        check_orders(res, SS[s], "run-up, streamed signal", 1);
        free(cap.t);
        gb_chain_result_destroy(res);
        gb_chain_result_destroy(held);
    }
}

/* channels at two rates stream one group after the other: each with its own resampler,
 * the times with the first group only; the same orders from either rate */
typedef struct group_capture {
    size_t calls[2], with_times, n[2];
} group_capture;

static int group_samples(void *ctx, const size_t *chan, size_t k, const double *const *y,
                         const double *t, size_t n)
{
    (void)y;
    group_capture *g = ctx;
    if (k != 1 || chan[0] > 1)
        return gb_error_set(GB_EINVAL, "capture: %zu channels", k);
    g->calls[chan[0]]++;
    g->n[chan[0]] += n;
    g->with_times += t != NULL;
    if (t != NULL && chan[0] != 0)
        return gb_error_set(GB_EINVAL, "capture: times with the second group");
    return GB_OK;
}

static void streamed_two_rates(void **state)
{
    fixture *f = *state;
    gb_channel tach, acc;
    assert_int_equal(gb_recording_get(f->runup, "tach", &tach), GB_OK);
    assert_int_equal(gb_recording_get(f->runup, "acc_S64", &acc), GB_OK);
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    assert_int_equal(gb_recording_add(rec, "tach", "V", FS, tach.data, tach.length), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 0, 1), GB_OK);
    assert_int_equal(gb_recording_add(rec, "acc", "m/s2", FS, acc.data, acc.length), GB_OK);
    /* every second sample: 48 kHz (order 48 at 3000 rpm is 2.4 kHz) */
    double *half = malloc((acc.length / 2) * sizeof *half);
    assert_non_null(half);
    for (size_t i = 0; i < acc.length / 2; i++)
        half[i] = acc.data[2 * i];
    assert_int_equal(gb_recording_add_owned(rec, "acc_half", "m/s2", FS / 2, half, acc.length / 2), GB_OK);
    const char *chan[] = { "acc", "acc_half" };
    gb_chain_options opt;
    options_for(&opt, 64, chan);
    opt.n_channels = 2;
    opt.max_speed_variation = INFINITY;
    group_capture g;
    memset(&g, 0, sizeof g);
    gb_chain_stream st = { NULL, group_samples, &g };
    gb_chain_result *res = gb_chain_stream_run(rec, &opt, &st);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    const size_t n = res->revolutions * 64;
    assert_int_equal(g.n[0], n);
    assert_int_equal(g.n[1], n);
    assert_int_equal(g.with_times, g.calls[0]);
    double worst = 0.0;
    for (size_t o = 1; o < 64 / 2 - 1; o++)
        worst = fmax(worst, fabs(res->channels[0].orders[o] - res->channels[1].orders[o]));
    printf("two rates, S = 64: orders of the 96 and 48 kHz channels within %.1e\n", worst);
    assert_true(worst <= ORDER_TOL);
    check_orders(res, 64, "run-up, streamed, 96 kHz of two rates", 0);
    gb_chain_result_destroy(res);
    gb_recording_destroy(rec);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(runup_orders_at_every_s),
        cmocka_unit_test(runup_streamed_at_every_s),
        cmocka_unit_test(streamed_two_rates),
        cmocka_unit_test(runup_tsa_is_refused_with_the_speed_range),
        cmocka_unit_test(steady_orders_at_every_s),
        cmocka_unit_test(span_selects_the_same_revolutions_at_every_s),
        cmocka_unit_test(edge_and_angle_references_agree_with_the_pulses),
        cmocka_unit_test(bad_spans_and_options_fail_with_their_code),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
