/* Check 3 against known answers (docs/validate.md "Check 3"): run-up tests of a campaign
 * whose bench is a simulation of a model with a lightly damped gear torsion mode (the
 * shipped model with beta 1e-4 s and a 0.3 kg m2 gear: 82.5 Hz, zeta 0.027, crossed by
 * twice the mesh order at 2475 rpm, `campbell`):
 *  (a) the bench is the model itself: correlation ~1, peak speeds and heights equal;
 *  (b) the bench's gear bearing is softer in y (1e8 -> 5e7 N/m): the resonance moves
 *      by the ratio of the crossing speeds gb_campbell_compute predicts, and check 3
 *      fails its peak-speed tolerance;
 *  (c) failure paths: a run-up test whose recording is steady, a steady test whose
 *      recording is a run-up, a run-up with no crossing in range ("no resonance in
 *      range", no number), bad keys and tolerances (GB_ECONFIG naming the line). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"

#include "gearbench/error.h"
#include "gearbench/bench.h"
#include "gearbench/model.h"
#include "gearbench/ordermap_run.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char *tmp;
static char params_path[4096];
static const char *const MODEL_SETS[] = { "damping.beta_s=1e-4", "inertia.gear_inertia_kgm2=0.3",
                                          "simulation.sample_rate_Hz=12800" };
#define N_SETS (sizeof MODEL_SETS / sizeof MODEL_SETS[0])
#define RAMP "ramp:1200:4000:4"

static void model_params(gb_params *p, const char *extra)
{
    gb_params_init(p);
    assert_int_equal(gb_params_load(p, params_path), GB_OK);
    for (size_t i = 0; i < N_SETS; i++)
        assert_int_equal(gb_params_set(p, MODEL_SETS[i]), GB_OK);
    if (extra != NULL)
        assert_int_equal(gb_params_set(p, extra), GB_OK);
    p->gear_torque_Nm = 8.0;
}

/* a bench recording: the model (with `extra`) over `law` ("" = steady at rpm) */
static void write_bench(const char *name, const char *extra, const char *law, double rpm, double secs)
{
    gb_params p;
    model_params(&p, extra);
    snprintf(p.speed_profile, sizeof p.speed_profile, "%s", law);
    p.worm_speed_rad_s = rpm * 2.0 * M_PI / 60.0;
    p.duration_s = secs;
    p.settle_s = 0.1;
    gb_recording *r = NULL;
    if (gb_simulate(&p, &r, NULL, NULL) != GB_OK)
        fail_msg("simulate: %s", gb_error_message());
    char path[4200];
    snprintf(path, sizeof path, "%s/%s.h5", tmp, name);
    assert_int_equal(gb_recording_write(r, path, NULL), GB_OK);
    gb_recording_destroy(r);
}

static const char *write_campaign(const char *name, const char *body)
{
    static char path[4200];
    snprintf(path, sizeof path, "%s/%s.ini", tmp, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "[campaign]\nparams = %s\n%s", params_path, body);
    fclose(f);
    return path;
}

static gb_campaign *load(const char *path)
{
    gb_campaign *c = gb_campaign_load(path);
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    for (size_t i = 0; i < N_SETS; i++)
        assert_int_equal(gb_campaign_set(c, MODEL_SETS[i]), GB_OK);
    return c;
}

static const char PAIRS[] = "[pairs]\nbearing_worm_y = bearing_worm_y\nbearing_gear_y = bearing_gear_y\n";

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL || gb_params_default_path(params_path, sizeof params_path) != GB_OK)
        return -1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

/* the gear-y cut of twice the mesh order */
static const gb_runup_cut *gear_y_2x(const gb_runup_result *r)
{
    for (size_t k = 0; k < r->n_cuts; k++)
        if (r->cuts[k].pair == 1 && r->cuts[k].multiple == 2.0)
            return &r->cuts[k];
    fail_msg("no gear-y 2x cut");
    return NULL;
}

static double campbell_2x(const char *extra);

/* (a) the model as its own bench: the law fitted to the tach is the ramp, every cut
 * correlates to 1, the resonance on 2x is at the same speed and height; its Campbell
 * diagram crosses 2x with the gear torsion mode where the model's own gives it */
static void model_as_bench(void **state)
{
    (void)state;
    write_bench("self", NULL, RAMP, 1200, 4.0);
    char body[1024];
    snprintf(body, sizeof body, "%s[test self]\nrecording = self.h5\nkind = runup\ngear_torque_Nm = 8\n",
             PAIRS);
    gb_campaign *c = load(write_campaign("self", body));
    assert_int_equal(c->n_tests, 0);
    assert_int_equal(c->n_runups, 1);
    assert_int_equal(c->n_runup_orders, 2);
    gb_validation *v = gb_validate_run(c, NULL);
    if (v == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(v->n_runups, 1);
    const gb_runup_result *r = &v->runups[0];
    assert_true(r->law_from_tach);
    double v0, v1, T;
    assert_int_equal(sscanf(r->speed_law, "ramp:%lf:%lf:%lf", &v0, &v1, &T), 3);
    /* the tach's window speeds about a straight line: the ramp to 0.1 rpm */
    assert_close(v0, 1200.0, 0.2, 0);
    assert_close(v1, 4000.0, 0.2, 0);
    assert_close(T, 4.0, 1e-9, 0);
    /* two pairs and the TE (the recording has both tachs), 1x and 2x each */
    assert_int_equal(r->n_cuts, 6);
    assert_int_equal(r->cuts[4].pair, 2);
    size_t judged = 0;
    for (size_t k = 0; k < r->n_cuts; k++) {
        const gb_runup_cut *cu = &r->cuts[k];
        print_message("cut %zu (pair %zu, %gx): r = %.6f, medians %.6g / %.6g, %s\n", k, cu->pair,
                      cu->multiple, cu->correlation, cu->exp_median, cu->num_median, cu->peak_note);
        judged += 1 + 2 * (size_t)cu->num_peak;
        assert_true(cu->correlation > 0.9999);
        assert_int_equal(cu->correlation_pass, 1);
        assert_int_equal(cu->n_used, r->n_grid);   /* no line frequency given */
        /* the forces to 1e-3; the TE, a difference of the two tachs' angles from their
         * pulses' sub-sample timing, to 1e-2 (measured 3.4e-3 at 1x) */
        assert_close(cu->exp_median, cu->num_median, 0, cu->pair < 2 ? 1e-3 : 1e-2);
    }
    const gb_runup_cut *cu = gear_y_2x(r);
    assert_true(cu->exp_peak && cu->num_peak);
    /* the peak within the grid's resolution of the model's: both sides are the same
     * simulation but for the law (fitted, within 0.1 rpm); the grid steps ~65 rpm */
    double step = r->rpm[1] - r->rpm[0];
    assert_true(fabs(cu->exp_peak_rpm - cu->num_peak_rpm) < 0.01 * step);
    assert_true(cu->peak_speed_difference < 1e-4);
    assert_close(cu->peak_ratio, 1.0, 1e-3, 0);
    assert_int_equal(cu->peak_speed_pass, 1);
    assert_int_equal(cu->peak_ratio_pass, 1);
    /* the run-up passes the 2x crossing campbell lists (2475 rpm) a little late, as a
     * swept resonance does: within 5 % */
    assert_true(cu->num_peak_rpm > 2475.0 && cu->num_peak_rpm < 1.05 * 2475.0);
    assert_true(r->pass);
    assert_true(v->pass);
    assert_int_equal(v->checks, judged);   /* the correlations, each peak's speed and height */
    assert_true(judged >= 6 + 2 * 2);
    assert_non_null(r->exp_map);
    assert_non_null(r->num_map);
    /* the diagram: the map of the maps' channel over the run-up's speeds, the crossings of
     * the model the test simulated (the campaign's --set overrides, 8 N m) */
    assert_string_equal(r->campbell_note, "");
    assert_non_null(r->campbell_map);
    assert_non_null(r->campbell);
    assert_true(r->campbell_map->frequency && r->campbell_map->n_rpm >= 3);
    assert_string_equal(r->campbell_map->channels[0].name, "bearing_gear_y");
    assert_close(r->campbell->rpm[0], r->campbell_map->rpm[0], 1e-9, 0);
    double x2 = NAN;
    for (size_t i = 0; i < r->campbell->n_crossings; i++)
        if (r->campbell->lines[r->campbell->crossings[i].line].harmonic == 2 && r->campbell->crossings[i].mode == 0)
            x2 = r->campbell->crossings[i].rpm;
    assert_close(x2, campbell_2x(NULL), 0, 1e-9);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* the 2x crossing of the gear torsion mode, from gb_campbell_compute */
static double campbell_2x(const char *extra)
{
    gb_params p;
    model_params(&p, extra);
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    gb_campbell_options o = { .rpm_min = 1200, .rpm_max = 4000, .n_speeds = 0, .harmonics = 2 };
    gb_campbell *cb = NULL;
    assert_int_equal(gb_campbell_compute(m, &o, &cb), GB_OK);
    double rpm = NAN;
    for (size_t i = 0; i < cb->n_crossings; i++)
        if (cb->lines[cb->crossings[i].line].harmonic == 2 && cb->crossings[i].mode == 0)
            rpm = cb->crossings[i].rpm;
    gb_campbell_destroy(cb);
    gb_model_destroy(m);
    assert_false(isnan(rpm));
    return rpm;
}

/* (b) a softer gear bearing on the bench: the peak moves as campbell says, and fails */
static void moved_resonance(void **state)
{
    (void)state;
    const char *soft = "stiffness.bearing_gear_y_N_per_m=5e7";
    write_bench("soft", soft, RAMP, 1200, 4.0);
    char body[1024];
    snprintf(body, sizeof body, "%s[test soft]\nrecording = soft.h5\nspeed_profile = %s\n"
             "gear_torque_Nm = 8\n", PAIRS, RAMP);
    gb_campaign *c = load(write_campaign("soft", body));
    gb_validation *v = gb_validate_run(c, NULL);
    if (v == NULL)
        fail_msg("%s", gb_error_message());
    const gb_runup_result *r = &v->runups[0];
    assert_false(r->law_from_tach);
    assert_string_equal(r->speed_law, RAMP);
    const gb_runup_cut *cu = gear_y_2x(r);
    assert_true(cu->exp_peak && cu->num_peak);
    double predicted = campbell_2x(soft) / campbell_2x(NULL);   /* 2095 / 2475 = 0.846 */
    double measured = cu->exp_peak_rpm / cu->num_peak_rpm;
    print_message("campbell: crossing ratio %.4f; check 3: peak ratio %.4f (bench %.0f, model %.0f rpm)\n",
                  predicted, measured, cu->exp_peak_rpm, cu->num_peak_rpm);
    assert_true(predicted < 0.87 && predicted > 0.82);
    /* within the cut's resolution: a grid step (~65 rpm) of ~2300 rpm is 3 %; the
     * parabola's peak is better, and the run-up delays both peaks alike */
    assert_close(measured, predicted, 0.015, 0);
    assert_close(cu->peak_speed_difference, 1.0 - measured, 1e-12, 0);
    assert_int_equal(cu->peak_speed_pass, 0);   /* 15 % > 5 % */
    assert_false(r->pass);
    assert_false(v->pass);
    assert_true(v->failed >= 1);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* (c) no crossing in range: a run-up to 2000 rpm never meets the mode (2x: 2475 rpm) */
static void no_crossing(void **state)
{
    (void)state;
    write_bench("low", NULL, "ramp:1200:2000:3", 1200, 3.0);
    char body[1024];
    snprintf(body, sizeof body, "%s[test low]\nrecording = low.h5\nkind = runup\ngear_torque_Nm = 8\n",
             PAIRS);
    gb_campaign *c = load(write_campaign("low", body));
    gb_validation *v = gb_validate_run(c, NULL);
    if (v == NULL)
        fail_msg("%s", gb_error_message());
    const gb_runup_result *r = &v->runups[0];
    size_t judged = 0;
    for (size_t k = 0; k < r->n_cuts; k++) {
        const gb_runup_cut *cu = &r->cuts[k];
        print_message("cut %zu: r = %.6f, %s\n", k, cu->correlation, cu->peak_note);
        assert_int_equal(strncmp(cu->peak_note, "no resonance in range", 21), 0);
        assert_false(cu->exp_peak || cu->num_peak);
        assert_true(isnan(cu->peak_speed_difference) && isnan(cu->peak_ratio));
        assert_true(isnan(cu->exp_peak_rpm) && isnan(cu->num_peak_rpm));
        assert_int_equal(cu->peak_speed_pass, -1);
        assert_int_equal(cu->peak_ratio_pass, -1);
        /* the forces rise with speed; the TE below its resonance may be flat (not judged) */
        if (cu->pair < 2)
            assert_int_equal(cu->correlation_pass, 1);
        else
            assert_true(cu->correlation_pass == 1 || (cu->correlation_pass == -1 &&
                                                      strstr(cu->peak_note, "flat over speed") != NULL));
        judged += cu->correlation_pass >= 0;
    }
    assert_true(judged >= 4);
    assert_int_equal(v->checks, judged);   /* the correlations only */
    assert_true(v->pass);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* (c) the declared kind against the recording */
static void kind_mismatch(void **state)
{
    (void)state;
    write_bench("steady", NULL, "", 2400, 1.5);
    char body[1024];
    snprintf(body, sizeof body, "%s[test s]\nrecording = steady.h5\nkind = runup\ngear_torque_Nm = 8\n",
             PAIRS);
    gb_campaign *c = load(write_campaign("k1", body));
    assert_null(gb_validate_run(c, NULL));
    assert_int_equal(gb_error_code(), GB_EDATA);
    print_message("%s\n", gb_error_message());
    assert_non_null(strstr(gb_error_message(), "k1.ini:8: test 's' is declared a run-up but its worm "
                                               "tach 'tach_worm' measures a steady"));
    gb_campaign_destroy(c);
    /* the run-up recording declared steady: the chain's refusal, with the test's line */
    snprintf(body, sizeof body, "%s[test r]\nrecording = self.h5\nworm_speed_rpm = 2600\n"
             "gear_torque_Nm = 8\n", PAIRS);
    c = load(write_campaign("k2", body));
    assert_null(gb_validate_run(c, NULL));
    assert_int_equal(gb_error_code(), GB_EDATA);
    print_message("%s\n", gb_error_message());
    assert_non_null(strstr(gb_error_message(), "k2.ini:6: test 'r' is declared steady but its bench "
                                               "recording"));
    assert_non_null(strstr(gb_error_message(), "kind = runup"));
    gb_campaign_destroy(c);
    /* a bench channel the recording lacks: the campaign's error, naming the test's line */
    c = load(write_campaign("k3", "[pairs]\nacc_nope = bearing_worm_y\n[test r]\nrecording = self.h5\n"
                                  "kind = runup\ngear_torque_Nm = 8\n"));
    assert_null(gb_validate_run(c, NULL));
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "k3.ini:6: run-up test 'r':"));
    assert_non_null(strstr(gb_error_message(), "acc_nope"));
    gb_campaign_destroy(c);
}

/* (c) bad keys and tolerances: GB_ECONFIG "FILE:LINE: ..." */
static void bad_keys(void **state)
{
    (void)state;
    static const struct {
        const char *text, *msg;
    } cases[] = {
        { "[tolerances]\nrunup_peak_ratio_max = 0.5\n", "bad.ini:4: runup_peak_ratio_max: '0.5' is not 'none' or a number in [1, 1e+06]" },
        { "[tolerances]\nrunup_correlation_min = 1.5\n", "bad.ini:4: runup_correlation_min: '1.5'" },
        { "[tolerances]\nrunup_peak_speed_max = fast\n", "bad.ini:4: runup_peak_speed_max: 'fast'" },
        { "[tolerances]\nrunup_peak_speed_max = 0.1\nrunup_peak_speed_max = 0.2\n", "bad.ini:5: tolerance 'runup_peak_speed_max' is given twice" },
        { "[tolerances]\nrunup_peak_sped_max = 0.1\n", "did you mean 'runup_peak_speed_max'?" },
        { "runup_orders = 1x,0x\n", "bad.ini:3: runup_orders: '1x,0x'" },
        { "runup_orders = 2x,2\n", "bad.ini:3: runup_orders: 2x is given twice" },
        { "line_frequency_hz = 0.5\n", "bad.ini:3: line_frequency_hz: '0.5'" },
        { "[test t]\nrecording = self.h5\nkind = fast\n", "bad.ini:5: test 't': kind: 'fast' is not steady or runup" },
        { "[test t]\nrecording = self.h5\nspeed_profile = ramp:1200:4000\ngear_torque_Nm = 8\n", "bad.ini:5: test 't': speed_profile:" },
        { "[test t]\nrecording = self.h5\nkind = runup\nworm_speed_rpm = 1200\ngear_torque_Nm = 8\n", "bad.ini:6: test 't' is a run-up: it has no single worm_speed_rpm" },
        { "[test t]\nrecording = self.h5\nkind = steady\nspeed_profile = tach\nworm_speed_rpm = 1200\ngear_torque_Nm = 8\n", "bad.ini:6: test 't' is declared steady (line 5) but has a speed_profile" },
        { "[test t]\nrecording = self.h5\nkind = runup\n", "bad.ini:3: test 't' has no gear_torque_Nm" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char body[1024];
        snprintf(body, sizeof body, "%s%s", cases[i].text, PAIRS);
        const char *path = write_campaign("bad", body);
        gb_campaign *c = gb_campaign_load(path);
        if (c != NULL)
            fail_msg("case %zu loaded", i);
        assert_int_equal(gb_error_code(), GB_ECONFIG);
        if (strstr(gb_error_message(), cases[i].msg) == NULL)
            fail_msg("case %zu: '%s' does not hold '%s'", i, gb_error_message(), cases[i].msg);
    }
    /* 'none' is accepted, and the defaults */
    char body[1024];
    snprintf(body, sizeof body, "runup_orders = 1, 3x\n[tolerances]\nrunup_correlation_min = none\n%s"
             "[test t]\nrecording = self.h5\nkind = runup\ngear_torque_Nm = 8\n", PAIRS);
    gb_campaign *c = gb_campaign_load(write_campaign("ok", body));
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    assert_true(isnan(c->tol.runup_correlation_min));
    assert_close(c->tol.runup_peak_speed_max, 0.05, 0, 0);
    assert_close(c->tol.runup_peak_ratio_max, 2.0, 0, 0);
    assert_int_equal(c->n_runup_orders, 2);
    assert_close(c->runup_orders[1], 3.0, 0, 0);
    assert_true(isnan(c->line_frequency_hz));
    assert_int_equal(c->runup_tolerance_line[0], 5);
    gb_campaign_destroy(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(model_as_bench),
        cmocka_unit_test(moved_resonance),
        cmocka_unit_test(no_crossing),
        cmocka_unit_test(kind_mismatch),
        cmocka_unit_test(bad_keys),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
