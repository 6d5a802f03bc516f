/* Transmission error from two encoders (paper Eq. 22, docs/tach.md): a known synthetic TE on
 * the gear angle through 25 ppr and 215 ppr band-limited trains, recovered in the TSA over
 * worm revolutions with the model's sign (the mesh compression delta of docs/model.md) in all
 * four hand/rotation cases; the linear-crossing artefact; what tape corrections do to the
 * TE (docs/tach.md); failure paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "synth_signals.h"

#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/geometry.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double FS = 25600.0;
enum { WPPR = 25, GPPR = 215, ZW = 1, ZG = 30, S = 256 };
static const double PHI_N = 20.0 * M_PI / 180.0, RW = 0.016, RG = 0.0452;

/* the synthetic TE: how far the gear lags its kinematic angle (rad), a function of the
 * worm angle */
static const double TE1 = 1e-5, TE2 = 3e-6, TE2_PHASE = 0.5;
static double te_gear_rad(double phw) { return TE1 * cos(phw) + TE2 * cos(2.0 * phw + TE2_PHASE); }

static gb_te_geometry geometry(void)
{
    gb_te_geometry g = { PHI_N, NAN, RW, RG, ZW, ZG };
    return g;
}

static double lead(void) { return atan((double)ZW / ZG * RG / RW); }
static double c2rg(void) { return cos(PHI_N) * cos(lead()) * RG; }

typedef struct bench {
    gb_speed_profile worm;
    double amp;               /* scale of the synthetic TE (0: rigid pair) */
    int hand, rotation;       /* C_H, C_R */
    const double *worm_tape, *gear_tape;
    double seconds;
    unsigned long long seed;
} bench;

/* model coordinates theta_w = C_R phi_w, theta_g = -C_H C_R phi_g (docs/model.md), with the gear
 * lagging its kinematic position by amp * te_gear_rad */
static void angles(const bench *b, double t, double *thw, double *thg)
{
    double phw = gb_profile_theta(&b->worm, t);
    double phg = phw * ZW / ZG - b->amp * te_gear_rad(phw);
    *thw = b->rotation * phw;
    *thg = -b->hand * b->rotation * phg;
}

typedef struct run {
    gb_tach *worm, *gear;
    double *tq;
    size_t revs;
    double tsa[S];       /* measured TE TSA, m */
    double truth[S];     /* the model's delta (rotational part) on the same grid, TSA */
    double phi_start;    /* true worm angle at the grid start, mod 2 pi */
} run;

static void tsa_of(const double *x, size_t revs, double *out)
{
    for (int j = 0; j < S; j++) {
        double s = 0.0;
        for (size_t r = 0; r < revs; r++)
            s += x[r * S + j];
        out[j] = s / (double)revs;
    }
}

/* order k of a TSA: A cos(k theta + phi) */
static void order(const double *x, int k, double *amp, double *phase)
{
    double re = 0.0, im = 0.0;
    for (int j = 0; j < S; j++) {
        re += x[j] * cos(2.0 * M_PI * k * j / S);
        im -= x[j] * sin(2.0 * M_PI * k * j / S);
    }
    *amp = 2.0 * hypot(re, im) / S;
    *phase = atan2(im, re);
}

static void remove_line(const double *t, double *y, size_t m)
{
    double st = 0, stt = 0, sy = 0, sty = 0;
    for (size_t j = 0; j < m; j++) {
        double u = t[j] - t[0];
        st += u; stt += u * u; sy += y[j]; sty += u * y[j];
    }
    double b = (m * sty - st * sy) / (m * stt - st * st), a = (sy - b * st) / m;
    for (size_t j = 0; j < m; j++)
        y[j] -= a + b * (t[j] - t[0]);
}

static void run_bench(const bench *b, const gb_tach_options *wopt, const gb_tach_options *gopt, run *r)
{
    size_t n = (size_t)(b->seconds * FS) + 1;
    double *thw = malloc(n * sizeof *thw), *thg = malloc(n * sizeof *thg);
    for (size_t i = 0; i < n; i++)
        angles(b, (double)i / FS, &thw[i], &thg[i]);
    gb_pulse_synth_options so;
    gb_test_train tw, tg;
    gb_pulse_synth_options_init(&so, WPPR);
    so.stripe_angles = b->worm_tape;
    assert_int_equal(gb_test_pulse_train_theta(thw, n, FS, &so, 0.02, b->seed, &tw), GB_OK);
    gb_pulse_synth_options_init(&so, GPPR);
    so.stripe_angles = b->gear_tape;
    assert_int_equal(gb_test_pulse_train_theta(thg, n, FS, &so, 0.02, b->seed + 1, &tg), GB_OK);
    r->worm = gb_tach_from_pulses(tw.x, tw.n, FS, wopt);
    assert_non_null(r->worm);
    r->gear = gb_tach_from_pulses(tg.x, tg.n, FS, gopt);
    assert_non_null(r->gear);
    double th0;
    assert_int_equal(gb_tach_angle_grid(r->worm, S, 0.02, &th0, &r->revs, &r->tq), GB_OK);
    size_t m = r->revs * S;
    double *te = malloc(m * sizeof *te), *tr = malloc(m * sizeof *tr);
    gb_te_geometry g = geometry();
    assert_int_equal(gb_te_compute(r->worm, r->gear, &g, r->tq, m, te), GB_OK);
    /* the model's compression, rotational part: R_w n_x theta_w - R_g n_y theta_g with
     * n = [C1 C_R, -C2 C_H C_R, C3] */
    const double C1 = cos(PHI_N) * sin(lead()), C2 = cos(PHI_N) * cos(lead());
    for (size_t j = 0; j < m; j++) {
        double w, gg;
        angles(b, r->tq[j], &w, &gg);
        tr[j] = RW * C1 * b->rotation * w + RG * C2 * b->hand * b->rotation * gg;
    }
    remove_line(r->tq, tr, m);
    double ph = gb_profile_theta(&b->worm, r->tq[0]);
    r->phi_start = ph - 2.0 * M_PI * floor(ph / (2.0 * M_PI));
    tsa_of(te, r->revs, r->tsa);
    tsa_of(tr, r->revs, r->truth);
    free(te);
    free(tr);
    free(thw);
    free(thg);
    gb_test_train_free(&tw);
    gb_test_train_free(&tg);
}

static void run_free(run *r)
{
    gb_tach_destroy(r->worm);
    gb_tach_destroy(r->gear);
    free(r->tq);
}

static double rms_diff(const double *a, const double *b)
{
    double s = 0.0;
    for (int j = 0; j < S; j++)
        s += (a[j] - b[j]) * (a[j] - b[j]);
    return sqrt(s / S);
}

static bench default_bench(void)
{
    bench b;
    memset(&b, 0, sizeof b);
    gb_speed_profile p = { 1800.0, 0.03, 0.7, 0.01, 1, 0.3 };
    b.worm = p;
    b.amp = 1.0;
    b.hand = b.rotation = 1;
    b.seconds = 6.0;
    b.seed = 5;
    return b;
}

/* a known TE through the whole chain: amplitude within a few percent at order 1, its
 * phase, and the sign: the gear lags its kinematic position by te_gear_rad, so the worm
 * leads and te = +C2 R_g te_gear_rad (the model's compression) */
static void test_te_known_synthetic(void **state)
{
    (void)state;
    bench b = default_bench();
    gb_tach_options wo, go;
    gb_tach_options_init(&wo, WPPR);
    gb_tach_options_init(&go, GPPR);
    run r;
    run_bench(&b, &wo, &go, &r);
    double a1, p1, a2, p2, e1, q1, e2, q2;
    order(r.tsa, 1, &a1, &p1);
    order(r.tsa, 2, &a2, &p2);
    order(r.truth, 1, &e1, &q1);
    order(r.truth, 2, &e2, &q2);
    print_message("TE order 1: %.4g m (truth %.4g), phase %.4f (truth %.4f); order 2: %.4g m "
                  "(truth %.4g), phase %.4f (truth %.4f); rms diff %.3g m; %zu revolutions\n",
                  a1, e1, p1, q1, a2, e2, p2, q2, rms_diff(r.tsa, r.truth), r.revs);
    /* the grid starts on a stripe edge (the first one detected: stripe 0 of an ideal tape
     * is arbitrary), at phi_start: cos(phi_start + 2 pi j / S) */
    assert_close(fmod(r.phi_start * WPPR / (2.0 * M_PI) + 0.5, 1.0), 0.5, 1e-3, 0.0);
    assert_close(e1, c2rg() * TE1, 0.0, 1e-3);
    assert_close(remainder(q1 - r.phi_start, 2.0 * M_PI), 0.0, 1e-3, 0.0);
    assert_close(e2, c2rg() * TE2, 0.0, 1e-3);
    assert_close(remainder(q2 - 2.0 * r.phi_start - TE2_PHASE, 2.0 * M_PI), 0.0, 1e-3, 0.0);
    assert_close(a1, e1, 0.0, 0.03);
    assert_close(remainder(p1 - q1, 2.0 * M_PI), 0.0, 0.03, 0.0);
    assert_close(a2, e2, 0.0, 0.10);
    assert_close(remainder(p2 - q2, 2.0 * M_PI), 0.0, 0.10, 0.0);
    assert_true(rms_diff(r.tsa, r.truth) < 0.05 * c2rg() * TE1);
    run_free(&r);
}


/* docs/model.md's four hand/rotation cases: the model's coordinates turn each way; every tach
 * reads its shaft in its direction of rotation, and the TE keeps the model's sign */
static void test_te_four_cases_same_sign(void **state)
{
    (void)state;
    const int hands[4] = { 1, 1, -1, -1 }, rots[4] = { 1, -1, 1, -1 };
    double first = NAN;
    for (int c = 0; c < 4; c++) {
        bench b = default_bench();
        b.hand = hands[c];
        b.rotation = rots[c];
        b.seconds = 3.0;
        b.seed = 50 + c;
        gb_tach_options wo, go;
        gb_tach_options_init(&wo, WPPR);
        gb_tach_options_init(&go, GPPR);
        run r;
        run_bench(&b, &wo, &go, &r);
        double a1, p1, e1, q1;
        order(r.tsa, 1, &a1, &p1);
        order(r.truth, 1, &e1, &q1);
        print_message("C_H %+d C_R %+d: order 1 %.4g m, phase %.4f (model delta %.4g m, %.4f)\n",
                      b.hand, b.rotation, a1, p1, e1, q1);
        assert_close(e1, c2rg() * TE1, 0.0, 1e-3);
        assert_close(a1, e1, 0.0, 0.03);
        assert_close(remainder(p1 - q1, 2.0 * M_PI), 0.0, 0.03, 0.0);
        /* the same physical TE, the same signed TSA relative to the worm angle */
        double rel = remainder(p1 - r.phi_start, 2.0 * M_PI);
        if (c == 0)
            first = rel;
        assert_close(rel, first, 0.03, 0.0);
        assert_true(rms_diff(r.tsa, r.truth) < 0.05 * c2rg() * TE1);
        run_free(&r);
    }
}

/* docs/tach.md: at 1800 rpm and 25.6 kHz the linear crossing's phase bias repeats with the
 * revolutions and survives the TSA; a rigid pair (no TE at all) shows it */
static void test_te_linear_crossing_artefact(void **state)
{
    (void)state;
    bench b = default_bench();
    b.amp = 0.0;
    b.worm.slow_amp = 0.0;
    b.worm.order_amp = 0.0;
    double rms[2];
    for (int k = 0; k < 2; k++) {
        gb_tach_options wo, go;
        gb_tach_options_init(&wo, WPPR);
        gb_tach_options_init(&go, GPPR);
        wo.edges.method = go.edges.method = k == 0 ? GB_EDGE_SINC : GB_EDGE_LINEAR;
        run r;
        run_bench(&b, &wo, &go, &r);
        double zero[S] = { 0 };
        rms[k] = rms_diff(r.tsa, zero);
        run_free(&r);
    }
    double ref = c2rg() * TE1 / sqrt(2.0);   /* rms of the synthetic TE's order 1 */
    print_message("rigid pair TE TSA rms: sinc %.3g m, linear %.3g m (a 1e-5 rad TE is %.3g m rms)\n",
                  rms[0], rms[1], ref);
    assert_true(rms[1] > 0.1 * ref);
    assert_true(rms[0] < 0.02 * ref);
    assert_true(rms[1] > 10.0 * rms[0]);
}

static void calibrate(const double *wtape, const double *gtape, double *wcal, double *gcal)
{
    /* an unloaded run: no TE, no synchronous speed fluctuation, a slow drift */
    bench c = default_bench();
    c.amp = 0.0;
    c.worm.order_amp = 0.0;
    c.worm.slow_amp = 0.005;
    c.worm.phase0 = 2.0;
    c.worm_tape = wtape;
    c.gear_tape = gtape;
    c.seconds = 6.0;
    c.seed = 77;
    gb_tach_options wo, go;
    gb_tach_options_init(&wo, WPPR);
    gb_tach_options_init(&go, GPPR);
    wo.tape_correction = wcal != NULL;
    go.tape_correction = gcal != NULL;
    run r;
    run_bench(&c, &wo, &go, &r);
    if (wcal != NULL)
        memcpy(wcal, gb_tach_stripe_angles(r.worm), WPPR * sizeof *wcal);
    if (gcal != NULL)
        memcpy(gcal, gb_tach_stripe_angles(r.gear), GPPR * sizeof *gcal);
    run_free(&r);
}

/* docs/tach.md: a real worm tape's errors swamp the TE; correcting the worm tape over worm
 * revolutions takes the worm-synchronous speed fluctuation for geometry and ruins the TE;
 * a calibration from an unloaded run restores it */
static void test_te_worm_tape(void **state)
{
    (void)state;
    double wtape[WPPR], wcal[WPPR];
    gb_test_tape(WPPR, 7, -0.03, 0.003, 42, wtape);
    calibrate(wtape, NULL, wcal, NULL);
    bench b = default_bench();
    b.worm_tape = wtape;
    double err[3], amp[3];
    for (int k = 0; k < 3; k++) {
        gb_tach_options wo, go;
        gb_tach_options_init(&wo, WPPR);
        gb_tach_options_init(&go, GPPR);
        wo.tape_correction = k == 1;
        wo.tape_angles = k == 2 ? wcal : NULL;
        run r;
        run_bench(&b, &wo, &go, &r);
        double p1, q1, e1;
        order(r.tsa, 1, &amp[k], &p1);
        order(r.truth, 1, &e1, &q1);
        err[k] = rms_diff(r.tsa, r.truth) / e1;
        run_free(&r);
    }
    print_message("worm tape: TE rms error / order-1 truth = %.3g uncorrected, %.3g corrected over "
                  "worm revolutions, %.3g calibrated\n", err[0], err[1], err[2]);
    assert_true(err[0] > 1.0);
    assert_true(err[1] > 1.0);
    assert_true(err[2] < 0.06);
    assert_close(amp[2], c2rg() * TE1, 0.0, 0.03);
}

/* the gear tape: its errors sit at gear orders, 30 of which make worm order 1 (Z_g = 30),
 * so they land on the TE. Correcting it over gear revolutions takes everything
 * gear-synchronous for geometry: the worm's once-per-revolution speed fluctuation (gear
 * order 30) and the mesh-order TE itself. A calibration from an unloaded run keeps it. */
static void test_te_gear_tape(void **state)
{
    (void)state;
    double gtape[GPPR], gcal[GPPR];
    gb_test_tape(GPPR, 100, 0.0, 0.003, 43, gtape);
    calibrate(NULL, gtape, NULL, gcal);
    double err[4], amp[4];
    for (int k = 0; k < 4; k++) {
        bench b = default_bench();
        b.gear_tape = gtape;
        if (k == 3) {
            /* no kinematic order 1, so only the TE is gear-synchronous; and a speed that
             * is steady over a gear revolution (1 s here: the 0.7 Hz, 3 % modulation of the
             * other runs biases the stripe shares, see gb_tape_estimate) */
            b.worm.order_amp = 0.0;
            b.worm.slow_amp = 0.005;
        }
        gb_tach_options wo, go;
        gb_tach_options_init(&wo, WPPR);
        gb_tach_options_init(&go, GPPR);
        go.tape_correction = k == 1 || k == 3;
        go.tape_angles = k == 2 ? gcal : NULL;
        run r;
        run_bench(&b, &wo, &go, &r);
        double p1, q1, e1;
        order(r.tsa, 1, &amp[k], &p1);
        order(r.truth, 1, &e1, &q1);
        err[k] = rms_diff(r.tsa, r.truth) / e1;
        run_free(&r);
    }
    const double a = c2rg() * TE1;
    print_message("gear tape: TE rms error / order-1 truth = %.3g uncorrected, %.3g corrected over "
                  "gear revolutions, %.3g calibrated; corrected without a kinematic order 1: "
                  "order 1 left %.3g of the truth\n", err[0], err[1], err[2], amp[3] / a);
    assert_true(err[0] > 0.2);
    assert_true(err[1] > 1.0);
    assert_true(err[2] < 0.06);
    assert_close(amp[2], a, 0.0, 0.03);
    assert_true(amp[3] < 0.1 * a);
}

static void test_te_failures(void **state)
{
    (void)state;
    double tw[200], tg[2000], aw[200], ag[2000];
    for (int i = 0; i < 200; i++)
        tw[i] = 0.001 * i;
    for (int i = 0; i < 2000; i++)
        tg[i] = 0.0005 * i + 0.01;   /* the gear edges start later */
    (void)aw;
    (void)ag;
    gb_tach_options o;
    gb_tach_options_init(&o, 10);
    gb_tach *w = gb_tach_from_edges(tw, 200, &o);
    gb_tach_options_init(&o, 300);
    gb_tach *g = gb_tach_from_edges(tg, 2000, &o);
    assert_non_null(w);
    assert_non_null(g);
    double tq[10], te[10];
    for (int j = 0; j < 10; j++)
        tq[j] = 0.02 + 0.01 * j;
    gb_te_geometry geo = geometry();
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_OK);
    tq[0] = 0.005;   /* before the gear's first edge */
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "gear"));
    tq[0] = 0.02;
    tq[9] = 0.5;     /* after the worm's last edge */
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "worm"));
    tq[9] = 0.11;
    geo.pressure_angle_rad = 0.0;
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_EINVAL);
    geo = geometry();
    geo.gear_radius_m = -1.0;
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_EINVAL);
    geo = geometry();
    geo.gear_teeth = 0;
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_EINVAL);
    geo = geometry();
    geo.lead_angle_rad = 2.0;
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_EINVAL);
    geo = geometry();
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 1, te), GB_EINVAL);
    assert_int_equal(gb_te_compute(NULL, g, &geo, tq, 10, te), GB_EINVAL);
    /* a given lead angle only scales the result by cos(lambda) */
    double te2[10];
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te), GB_OK);
    geo.lead_angle_rad = 0.2;
    assert_int_equal(gb_te_compute(w, g, &geo, tq, 10, te2), GB_OK);
    for (int j = 0; j < 10; j++)
        assert_close(te2[j], te[j] * cos(0.2) / cos(lead()), 1e-15, 1e-12);
    gb_tach_destroy(w);
    gb_tach_destroy(g);
}

/* gb_te_run (docs/tach.md "The TE pipeline"): the known TE at order 1, the window (whole
 * worm revolutions from stripe 0 within the gear's edges, as many as fit), the grid on its
 * opening edge, and the TE/TSA of gb_te_compute on that grid to the bit. */
static void test_te_run_known(void **state)
{
    (void)state;
    bench b = default_bench();
    gb_tach_options wo, go;
    gb_tach_options_init(&wo, WPPR);
    gb_tach_options_init(&go, GPPR);
    run r;
    run_bench(&b, &wo, &go, &r);
    gb_te_options o;
    gb_te_options_init(&o);
    o.geom = geometry();
    o.samples_per_rev = S;
    gb_te_result *res = gb_te_run(r.worm, r.gear, &o);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(res->samples_per_rev, S);
    assert_int_equal(res->mesh_order, ZW);
    assert_close(res->lead_angle_rad, lead(), 0.0, 1e-15);
    assert_close(res->index, c2rg() * TE1, 0.0, 0.02);
    assert_close(res->speed_ratio, (double)ZG / ZW, 0.0, 1e-3);
    /* the window: its edges are worm edges of one stripe, inside the gear's edges, and one
     * more revolution would leave them */
    const double *tw = gb_tach_edge_times(r.worm), *tg = gb_tach_edge_times(r.gear);
    const size_t nw = gb_tach_edge_count(r.worm), ng = gb_tach_edge_count(r.gear);
    size_t k0 = 0;
    while (k0 < nw && tw[k0] != res->first_edge_s)
        k0++;
    assert_true(k0 < nw);
    assert_true(k0 + res->revolutions * WPPR < nw);
    assert_true(tw[k0 + res->revolutions * WPPR] == res->last_edge_s);
    assert_true(res->first_edge_s >= tg[0] && res->last_edge_s <= tg[ng - 1]);
    assert_true(k0 < WPPR || tw[k0 - WPPR] < tg[0]);
    assert_true(k0 + (res->revolutions + 1) * WPPR >= nw ||
                tw[k0 + (res->revolutions + 1) * WPPR] > tg[ng - 1]);
    assert_close(res->t_query[0], res->first_edge_s, 1e-12, 0.0);
    /* the same TE as gb_te_compute + gb_tsa_compute on its grid */
    const size_t m = res->revolutions * S;
    double *te = malloc(m * sizeof *te), tsa[S];
    assert_int_equal(gb_te_compute(r.worm, r.gear, &o.geom, res->t_query, m, te), GB_OK);
    assert_int_equal(gb_tsa_compute(te, res->revolutions, S, tsa), GB_OK);
    assert_memory_equal(te, res->te, m * sizeof *te);
    assert_memory_equal(tsa, res->tsa, sizeof tsa);
    free(te);
    /* --from/--to: only the revolutions whose edges lie in the span */
    o.from_s = 1.0;
    o.to_s = 2.0;
    gb_te_result *cut = gb_te_run(r.worm, r.gear, &o);
    assert_non_null(cut);
    assert_true(cut->first_edge_s >= 1.0 && cut->last_edge_s <= 2.0);
    assert_true(cut->first_edge_s - 1.0 < 1.0 / 30.0 && 2.0 - cut->last_edge_s < 2.0 / 30.0);
    assert_close(cut->index, c2rg() * TE1, 0.0, 0.05);
    gb_te_result_destroy(cut);
    gb_te_result_destroy(res);
    gb_te_result_destroy(NULL);
    run_free(&r);
}

/* drop_signal: the TE's TSA made a block of revolutions at a time without the signal, the
 * same bits as the kept signal's: about 178 revolutions at S = 256 (one block), 1024
 * (blocks of 64: three, the last short) and 16384 (blocks of 4: 45) */
static void test_te_run_drop_signal(void **state)
{
    (void)state;
    bench b = default_bench();
    gb_tach_options wo, go;
    gb_tach_options_init(&wo, WPPR);
    gb_tach_options_init(&go, GPPR);
    run r;
    run_bench(&b, &wo, &go, &r);
    const size_t sizes[] = { S, 1024, 16384 };
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        gb_te_options o;
        gb_te_options_init(&o);
        o.geom = geometry();
        o.samples_per_rev = sizes[i];
        gb_te_result *keep = gb_te_run(r.worm, r.gear, &o);
        o.drop_signal = 1;
        gb_te_result *drop = gb_te_run(r.worm, r.gear, &o);
        if (keep == NULL || drop == NULL)
            fail_msg("%s", gb_error_message());
        assert_true(i == 0 || keep->revolutions > 65536 / sizes[i]);   /* more than one block */
        assert_true(i == 0 || keep->revolutions % (65536 / sizes[i]) != 0);  /* the last short */
        assert_null(drop->te);
        assert_null(drop->t_query);
        assert_int_equal(drop->revolutions, keep->revolutions);
        assert_memory_equal(drop->tsa, keep->tsa, sizes[i] * sizeof *keep->tsa);
        assert_memory_equal(drop->orders, keep->orders, sizes[i] / 2 * sizeof *keep->orders);
        assert_memory_equal(&drop->index, &keep->index, sizeof keep->index);
        assert_memory_equal(&drop->mean_rpm, &keep->mean_rpm, sizeof keep->mean_rpm);
        assert_true(drop->first_edge_s == keep->first_edge_s && drop->last_edge_s == keep->last_edge_s);
        gb_te_result_destroy(keep);
        gb_te_result_destroy(drop);
    }
    run_free(&r);
}

/* the stream's checks: the geometry at create, times outside the tachs, too few values */
static void test_te_stream_failures(void **state)
{
    (void)state;
    bench b = default_bench();
    gb_tach_options wo, go;
    gb_tach_options_init(&wo, WPPR);
    gb_tach_options_init(&go, GPPR);
    run r;
    run_bench(&b, &wo, &go, &r);
    gb_te_geometry g = geometry();
    g.worm_radius_m = 0.0;
    assert_null(gb_te_stream_create(r.worm, r.gear, &g));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_te_stream_create(NULL, r.gear, &g));
    g = geometry();
    gb_te_stream *st = gb_te_stream_create(r.worm, r.gear, &g);
    assert_non_null(st);
    double a, bb, tc, t[2] = { -1.0, 0.0 }, v[2];
    assert_int_equal(gb_te_stream_line(st, &a, &bb, &tc), GB_EINVAL);   /* nothing summed */
    assert_int_equal(gb_te_stream_raw(st, t, 2, v), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "outside the edges"));
    gb_te_stream_destroy(st);
    gb_te_stream_destroy(NULL);
    gb_te_stream_rewind(NULL);
    run_free(&r);
}

/* gb_te_run's refusals, with their codes and messages */
static void test_te_run_failures(void **state)
{
    (void)state;
    bench b = default_bench();
    b.seconds = 2.0;
    gb_tach_options wo, go;
    gb_tach_options_init(&wo, WPPR);
    gb_tach_options_init(&go, GPPR);
    run r;
    run_bench(&b, &wo, &go, &r);
    gb_te_options o;
    gb_te_options_init(&o);
    o.geom = geometry();
    o.samples_per_rev = S;
    o.worm_name = "tw";
    o.gear_name = "tg";
    assert_null(gb_te_run(r.gear, r.worm, &o));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "the tachs look swapped: --worm-tach tw is turning 30 times "
                                                "slower than --gear-tach tg"));
    o.geom.gear_teeth = 31;
    assert_null(gb_te_run(r.worm, r.gear, &o));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "the measured speed ratio worm/gear is 30"));
    o.max_ratio_error = INFINITY;   /* not checked: the TE is computed */
    gb_te_result *res = gb_te_run(r.worm, r.gear, &o);
    assert_non_null(res);
    gb_te_result_destroy(res);
    o.geom = geometry();
    o.from_s = 100.0;
    o.to_s = 101.0;
    assert_null(gb_te_run(r.worm, r.gear, &o));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "no whole worm revolution lies within --from 100 s --to 101 s"));
    o.from_s = 0.0;
    o.to_s = INFINITY;
    o.samples_per_rev = 2;
    assert_null(gb_te_run(r.worm, r.gear, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o.samples_per_rev = S;
    assert_null(gb_te_run(NULL, r.gear, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_te_run(r.worm, r.gear, NULL));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    run_free(&r);
}

/* tan(lambda) = Z_w R_g / (Z_g R_w), and NAN outside its domain */
static void test_lead_angle(void **state)
{
    (void)state;
    assert_close(gb_worm_lead_angle(ZW, ZG, RW, RG), atan2(ZW * RG, ZG * RW), 0.0, 1e-15);
    assert_close(tan(gb_worm_lead_angle(2, 41, 0.02, 0.1)), 2.0 * 0.1 / (41 * 0.02), 0.0, 1e-14);
    assert_true(isnan(gb_worm_lead_angle(0, ZG, RW, RG)));
    assert_true(isnan(gb_worm_lead_angle(ZW, 0, RW, RG)));
    assert_true(isnan(gb_worm_lead_angle(ZW, ZG, 0.0, RG)));
    assert_true(isnan(gb_worm_lead_angle(ZW, ZG, RW, NAN)));
    assert_string_equal(gb_te_tape_name(GB_TE_TAPE_CALIBRATED), "calibrated");
    assert_string_equal(gb_te_tape_name((gb_te_tape)7), "?");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_te_known_synthetic),
        cmocka_unit_test(test_te_four_cases_same_sign),
        cmocka_unit_test(test_te_linear_crossing_artefact),
        cmocka_unit_test(test_te_worm_tape),
        cmocka_unit_test(test_te_gear_tape),
        cmocka_unit_test(test_te_failures),
        cmocka_unit_test(test_te_run_known),
        cmocka_unit_test(test_te_run_drop_signal),
        cmocka_unit_test(test_te_stream_failures),
        cmocka_unit_test(test_te_run_failures),
        cmocka_unit_test(test_lead_angle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
