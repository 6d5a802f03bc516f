/* The model's TE through the tape calibration (docs/fit.md, "The TE through the
 * calibration"): a bench that is the model itself, its worm tach made through a printed
 * tape (a 3 % butt joint, 0.3 % rms printing errors, mounted at 1.234 rad) in the
 * tests and in an unloaded calibration run at 1200 rpm. The tape geometry estimated at
 * 1200 rpm does not hold at the tests' 2400 rpm (the pulses' band-limited edges move
 * with the speed), so the bench TE carries a residual the model with ideal tapes lacks.
 * Known answers: the TE's weight is its measured spread between revolutions per order
 * (docs/fit.md, "Weights"), not the floor; the residual is far above it (the fit's TE
 * term at the truth above 1e3 with the model's tapes ideal); the validation finds the
 * tape's phase on the shaft (to a stripe, within 0.02 rad: the pulses' detection lag,
 * the same on both sides, moves it); and the model put through the same calibration
 * reproduces the bench's TE: check-1 TE correlation above 0.9999, and the TE term at
 * the truth below 3 % of what it was. Measured: 9.8e4 -> 120 (reduced chi2). What is
 * left, 0.05 to 0.25 nm at orders 1 to 12, is the model's tape: its stripes are the
 * bench's calibrated ones, which hold the calibration run's detection delays, and its
 * phase is found to 1.8e-3 rad; the TE term needs both right (docs/fit.md: 0.76 with
 * the phase exact and the tape printed as the calibration's fixed point). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"

#include "gearbench/error.h"
#include "gearbench/bench.h"
#include "gearbench/fit.h"
#include "gearbench/synth.h"
#include "gearbench/tach.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

enum { S = 1024, PPR = 25, NPAIR = 2 };
static const double RPM = 2400, TORQUE = 4, CAL_RPM = 1200, FS = 12800, PHASE = 1.234;
static const double BENCH_SETTLE = 0.137, BENCH_DURATION = 1.3, CAL_DURATION = 3.0;
static const char *const BENCH_CH[NPAIR] = {"acc_worm_y", "acc_gear_y"};
static const char *const MODEL_CH[NPAIR] = {"bearing_worm_y", "bearing_gear_y"};

static char *tmp;
static gb_params base;
static double tape[PPR];



/* the model at (rpm, torque), its worm tach through the printed tape when `printed`,
 * the forces renamed to bench channels */
static void write_bench(double rpm, double torque, double settle, double duration, int printed,
                        const char *path)
{
    gb_params p = base;
    p.worm_speed_rad_s = rpm * 2 * M_PI / 60;
    p.gear_torque_Nm = torque;
    p.settle_s = settle;
    p.duration_s = duration;
    gb_recording *sim = NULL;
    if (gb_simulate(&p, &sim, NULL, NULL) != GB_OK)
        fail_msg("simulate: %s", gb_error_message());
    gb_recording *b = gb_recording_create();
    assert_non_null(b);
    gb_channel ch, th;
    assert_int_equal(gb_recording_get(sim, "tach_worm", &ch), GB_OK);
    double *x = malloc(ch.length * sizeof *x);
    assert_non_null(x);
    memcpy(x, ch.data, ch.length * sizeof *x);
    if (printed) {
        assert_int_equal(gb_recording_get(sim, "theta_worm", &th), GB_OK);
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, PPR);
        so.stripe_angles = tape;
        so.phase = PHASE;
        assert_int_equal(gb_pulse_synthesize(th.data, th.length, th.sample_rate, x, ch.length, ch.sample_rate,
                                             &so, NULL, NULL), GB_OK);
    }
    assert_int_equal(gb_recording_add_owned(b, "tach_worm", "V", ch.sample_rate, x, ch.length), GB_OK);
    assert_int_equal(gb_recording_set_ppr(b, 0, PPR), GB_OK);
    assert_int_equal(gb_recording_get(sim, "tach_gear", &ch), GB_OK);
    assert_int_equal(gb_recording_add(b, "tach_gear", "V", ch.sample_rate, ch.data, ch.length), GB_OK);
    assert_int_equal(gb_recording_set_ppr(b, 1, ch.ppr), GB_OK);
    for (int k = 0; k < NPAIR; k++) {
        assert_int_equal(gb_recording_get(sim, MODEL_CH[k], &ch), GB_OK);
        assert_int_equal(gb_recording_add(b, BENCH_CH[k], "m/s^2", ch.sample_rate, ch.data, ch.length), GB_OK);
    }
    assert_int_equal(gb_recording_set_meta_number(b, "torque_Nm", torque), GB_OK);
    assert_int_equal(gb_recording_write(b, path, NULL), GB_OK);
    gb_recording_destroy(b);
    gb_recording_destroy(sim);
}

static gb_campaign *campaign(const char *name, const char *bench, int calibrated)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s.ini", tmp, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "[campaign]\nname = %s\nparams = params.ini\nsamples_per_rev = %d\n%s[pairs]\n", name, S,
            calibrated ? "tape_calibration = cal.h5\n" : "");
    for (int k = 0; k < NPAIR; k++)
        fprintf(f, "%s = %s\n", BENCH_CH[k], MODEL_CH[k]);
    fprintf(f, "[test t2400]\nrecording = %s\nworm_speed_rpm = %g\ngear_torque_Nm = %g\n", bench, RPM, TORQUE);
    fclose(f);
    gb_campaign *c = gb_campaign_load(path);
    if (c == NULL)
        fail_msg("campaign: %s", gb_error_message());
    return c;
}

/* orders 1..40 of x[S] as (re, im) */
static void low40(const double *x, double *out)
{
    for (int k = 1; k <= 40; k++) {
        double a = 0.0, b = 0.0;
        for (size_t j = 0; j < S; j++) {
            double w = 2.0 * M_PI * (double)((k * j) % S) / S;
            a += x[j] * cos(w);
            b -= x[j] * sin(w);
        }
        out[2 * (k - 1)] = a;
        out[2 * (k - 1) + 1] = b;
    }
}

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return -1;
    gb_test_write_validation_surface(gb_test_path(tmp, "surface.csv"));
    gb_params_init(&base);
    char def[4096];
    if (gb_params_default_path(def, sizeof def) != GB_OK || gb_params_load(&base, def) != GB_OK)
        return -1;
    snprintf(base.mesh_surface, sizeof base.mesh_surface, "%s", gb_test_path(tmp, "surface.csv"));
    base.mesh_constant_N_per_m = 0;
    base.sample_rate_Hz = FS;
    base.settle_s = 0.1;
    base.duration_s = 0.5;
    base.rtol = 1e-10;   /* the simulations' own error far below the TE's noise floor */
    base.atol = 1e-15;
    gb_test_write_params(&base, gb_test_path(tmp, "params.ini"));
    gb_tape_errors e = { .joint_fraction = 0.03, .print_sigma = 0.003 };
    gb_rng r;
    gb_rng_seed(&r, 7, 1);
    if (gb_tape_synth_angles(PPR, &e, &r, tape) != GB_OK)
        return -1;
    write_bench(CAL_RPM, 0.0, 0.1, CAL_DURATION, 1, gb_test_path(tmp, "cal.h5"));
    write_bench(RPM, TORQUE, BENCH_SETTLE, BENCH_DURATION, 1, gb_test_path(tmp, "printed.h5"));
    write_bench(RPM, TORQUE, BENCH_SETTLE, BENCH_DURATION, 0, gb_test_path(tmp, "ideal.h5"));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static void test_te_through_calibration(void **state)
{
    (void)state;
    gb_campaign *c = campaign("printed", "printed.h5", 1), *ci = campaign("ideal", "ideal.h5", 0);
    gb_validate_options vo;
    gb_validate_options_init(&vo);
    vo.jobs = 2;
    gb_validation *v = gb_validate_run(c, &vo), *vi = gb_validate_run(ci, &vo);
    if (v == NULL || vi == NULL)
        fail_msg("validate: %s", gb_error_message());
    assert_non_null(v->model_tapes.worm_angles);
    assert_close(v->calibration_rpm, CAL_RPM, 0, 1e-4);
    assert_close(v->calibration_duration_s, CAL_DURATION, 0, 1e-3);
    assert_close(v->calibration_torque_Nm, 0.0, 0, 0);
    /* the tape's phase, found on the TE: the calibration's stripe 0 (the stripe its
     * first edge happened to be) sits at PHASE + tape[k] on the worm, for some k */
    double dphi = INFINITY;
    for (int k = 0; k < PPR; k++)
        if (fabs(remainder(v->model_tape_phase - PHASE - tape[k], 2 * M_PI)) < fabs(dphi))
            dphi = remainder(v->model_tape_phase - PHASE - tape[k], 2 * M_PI);
    print_message("tape phase %.5f rad: %.3g rad from a stripe of the tape mounted at %.5f\n",
                  v->model_tape_phase, dphi, PHASE);
    assert_true(fabs(dphi) < 2e-2);
    /* the bench's TE through the calibrated printed tape against the same run with an
     * ideal tape (no calibration needed): the residual the calibration at 1200 rpm leaves
     * at 2400 rpm, over the orders 1..40 the fit compares */
    const gb_test_result *t = &v->tests[0], *ti = &vi->tests[0];
    double tr[2 * 40], ti_[2 * 40];
    low40(t->exp.te_tsa, tr);
    low40(ti->exp.te_tsa, ti_);
    print_message("check 1 TE: correlation %.7f, nrmse %.5f (the model through the calibration)\n",
                  t->te.correlation, t->te.nrmse);

    gb_fit_free fr;
    assert_int_equal(gb_fit_free_parse("damping.beta_s", &fr), GB_OK);
    gb_fit_options fo;
    gb_fit_options_init(&fo);
    fo.jobs = 2;
    fo.max_iter = 1;
    fo.use_shapes = fo.use_trends = 0;
    gb_fit_result *r = NULL;
    if (gb_fit_run(c, &fr, 1, &fo, &r) != GB_OK)
        fail_msg("fit: %s", gb_error_message());
    double sigma = r->te_noise[0], red = r->chi2_start / (double)r->n_te;
    assert_int_equal(r->n_te_orders, 40);
    /* the TE's noise is measured, not the floor: the bench (the model) has no noise, but
     * its gear edges fall on the sample clock in a pattern of 6 worm revolutions (2400
     * rpm, 12.8 kHz, 215 ppr: 43 gear pulses in 1920 samples), so the revolutions
     * differ by the edges' detection error; the floor is 1e-3 of the TSA's rms as a
     * white noise. Before the revolutions were kept for it the weight was the floor */
    double ss = 0.0;
    for (int j = 0; j < 80; j++)
        ss += tr[j] * tr[j];
    double floor_white = 1e-3 * sqrt(2.0 * ss) / S;
    assert_true(sigma > 2.0 * floor_white);
    /* the fit's residuals of the ideal-tape TE against the bench's, weighted as the fit
     * weights them (te_order_noise): what the TE term at the truth was with the model's
     * tapes ideal (docs/fit.md, "Objective"), aligned by the ideal run's TE against the
     * printed one (check 1 of ci's model is another start phase): the best whole-sample
     * shift */
    double best = INFINITY;
    for (size_t sh = 0; sh < S; sh++) {
        double c2 = 0.0;
        for (int k = 1; k <= 40; k++) {
            double w = -2.0 * M_PI * k * (double)sh / S, c = cos(w), sn = sin(w);
            double ar = ti_[2 * (k - 1)] * c - ti_[2 * (k - 1) + 1] * sn, ai = ti_[2 * (k - 1)] * sn + ti_[2 * (k - 1) + 1] * c;
            double sg = r->te_order_noise[k - 1] * S / 2.0;   /* amplitude units -> DFT */
            c2 += ((tr[2 * (k - 1)] - ar) * (tr[2 * (k - 1)] - ar) +
                   (tr[2 * (k - 1) + 1] - ai) * (tr[2 * (k - 1) + 1] - ai)) / (sg * sg);
        }
        best = fmin(best, c2);
    }
    double before = best / (double)r->n_te;
    print_message("TE noise %.4g m (white equivalent; the floor %.4g m), order 1 %.4g, order 10 %.4g m; "
                  "TE term at the truth: reduced chi2 %.4g through the calibration, %.4g with ideal "
                  "model tapes\n", sigma, floor_white, r->te_order_noise[0], r->te_order_noise[9], red,
                  before);
    /* the residual is far above the noise (tens of noise units per order), and the model
     * through the same calibration removes all but a few per cent of its chi2 */
    assert_true(before > 1e3);
    if (!(red < 3e-2 * before))
        fail_msg("the TE term's reduced chi2 at the truth is %.4g (%.4g with ideal model tapes)", red, before);
    /* and check 1 sees it: the TE reproduced in shape */
    assert_true(t->te.correlation > 0.9999);
    gb_fit_result_destroy(r);
    gb_validation_destroy(v);
    gb_validation_destroy(vi);
    gb_campaign_destroy(c);
    gb_campaign_destroy(ci);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_te_through_calibration),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
