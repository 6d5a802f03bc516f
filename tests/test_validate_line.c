/* Check 1 with the line orders left out (docs/validate.md, "Line pick-up"): a bench that
 * is the model itself with known perturbed parameters (both masses +10 %, the worm's y
 * bearing -20 %, beta x 2) and a 50 Hz mains pick-up with its harmonics added to every
 * accelerometer channel. With the campaign's line_frequency_hz the worm orders on a line
 * harmonic are left out of the channels' check 1, on both sides, by the rule the fit
 * uses: then the true parameters score at least as well as the start on every check-1
 * correlation (the criterion of a fit's "after" against its "before"), and reproduce the
 * bench's channel shapes to the chain's accuracy; without it the pick-up on orders 5,
 * 10 (2400 rpm) and 10 (2100 rpm) lowers the true parameters' channel correlations. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"

#include "gearbench/error.h"
#include "gearbench/results.h"
#include "gearbench/bench.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

enum { NT = 2, S = 1000, NPAIR = 6, NH = 8 };
static const double RPM[NT] = {2400, 2100};
static const char *const NAMES[NT] = {"2400rpm_4Nm", "2100rpm_4Nm"};
static const double TORQUE = 4.0, BENCH_DURATION = 1.3, BENCH_SETTLE = 0.137, FS = 12800.0;
static const double LINE_HZ = 50.0;
static const char *const BENCH_CH[NPAIR] = {"acc_worm_x", "acc_worm_y", "acc_worm_z",
                                            "acc_gear_x", "acc_gear_y", "acc_gear_z"};
static const char *const MODEL_CH[NPAIR] = {"bearing_worm_x", "bearing_worm_y", "bearing_worm_z",
                                            "bearing_gear_x", "bearing_gear_y", "bearing_gear_z"};

static char *tmp;

/* a smooth mesh stiffness with a mesh-order fluctuation (as tests/test_validate.c) */


/* the bench: the true model, another start phase (settle), the bearing forces renamed
 * to accelerometers and each given a mains pick-up: harmonics m = 1..8 of 50 Hz, of
 * amplitude 0.5 / m times the channel's rms about its mean, random phases */
static void write_bench(const gb_params *truth, double rpm, const char *path, unsigned *seed)
{
    gb_params p = *truth;
    p.worm_speed_rad_s = rpm * 2 * M_PI / 60;
    p.gear_torque_Nm = TORQUE;
    p.settle_s = BENCH_SETTLE;
    p.duration_s = BENCH_DURATION;
    gb_recording *sim = NULL;
    if (gb_simulate(&p, &sim, NULL, NULL) != GB_OK)
        fail_msg("simulate: %s", gb_error_message());
    gb_recording *b = gb_recording_create();
    assert_non_null(b);
    gb_channel ch;
    const char *tachs[2] = {"tach_worm", "tach_gear"};
    for (int k = 0; k < 2; k++) {
        assert_int_equal(gb_recording_get(sim, tachs[k], &ch), GB_OK);
        assert_int_equal(gb_recording_add(b, tachs[k], "V", ch.sample_rate, ch.data, ch.length), GB_OK);
        assert_int_equal(gb_recording_set_ppr(b, (size_t)k, ch.ppr), GB_OK);
    }
    for (int k = 0; k < NPAIR; k++) {
        assert_int_equal(gb_recording_get(sim, MODEL_CH[k], &ch), GB_OK);
        double mean = 0.0, ss = 0.0;
        for (size_t i = 0; i < ch.length; i++)
            mean += ch.data[i];
        mean /= (double)ch.length;
        for (size_t i = 0; i < ch.length; i++)
            ss += (ch.data[i] - mean) * (ch.data[i] - mean);
        double rms = sqrt(ss / (double)ch.length), phase[NH];
        for (int m = 0; m < NH; m++)
            phase[m] = 2 * M_PI * (rand_r(seed) / (RAND_MAX + 1.0));
        double *y = malloc(ch.length * sizeof *y);
        assert_non_null(y);
        for (size_t i = 0; i < ch.length; i++) {
            double t = (double)i / ch.sample_rate;
            y[i] = ch.data[i];
            for (int m = 0; m < NH; m++)
                y[i] += 0.5 * rms / (m + 1) * cos(2 * M_PI * LINE_HZ * (m + 1) * t + phase[m]);
        }
        assert_int_equal(gb_recording_add_owned(b, BENCH_CH[k], "m/s^2", ch.sample_rate, y, ch.length), GB_OK);
    }
    assert_int_equal(gb_recording_write(b, path, NULL), GB_OK);
    gb_recording_destroy(b);
    gb_recording_destroy(sim);
}

static gb_validation *validate(const char *params, const char *line)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s_%s.ini", tmp, params, line ? "line" : "noline");
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "[campaign]\nname = line pick-up\nparams = %s.ini\nsamples_per_rev = %d\n%s%s%s[pairs]\n",
            params, S, line ? "line_frequency_hz = " : "", line ? line : "", line ? "\n" : "");
    for (int k = 0; k < NPAIR; k++)
        fprintf(f, "%s = %s\n", BENCH_CH[k], MODEL_CH[k]);
    for (int i = 0; i < NT; i++)
        fprintf(f, "[test %s]\nrecording = bench/%s.h5\nworm_speed_rpm = %g\ngear_torque_Nm = %g\n",
                NAMES[i], NAMES[i], RPM[i], TORQUE);
    fclose(f);
    gb_campaign *c = gb_campaign_load(path);
    if (c == NULL)
        fail_msg("campaign: %s", gb_error_message());
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    opt.jobs = 2;
    gb_validation *v = gb_validate_run(c, &opt);
    if (v == NULL)
        fail_msg("validate: %s", gb_error_message());
    return v;
}

static void destroy(gb_validation *v)
{
    const gb_campaign *c = v->campaign;
    gb_validation_destroy(v);
    gb_campaign_destroy((gb_campaign *)c);
}

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return -1;
    gb_test_write_validation_surface(gb_test_path(tmp, "surface.csv"));
    gb_params base;
    gb_params_init(&base);
    char def[4096];
    if (gb_params_default_path(def, sizeof def) != GB_OK || gb_params_load(&base, def) != GB_OK)
        return -1;
    snprintf(base.mesh_surface, sizeof base.mesh_surface, "%s", gb_test_path(tmp, "surface.csv"));
    base.mesh_constant_N_per_m = 0;
    base.sample_rate_Hz = FS;
    base.settle_s = 0.1;
    base.duration_s = 0.5;
    gb_params truth = base;
    truth.worm_mass_kg *= 1.1;
    truth.gear_mass_kg *= 1.1;
    truth.bearing_worm_N_per_m[1] = 0.8 * base.bearing_N_per_m;
    truth.beta_s *= 2.0;
    gb_test_write_params(&base, gb_test_path(tmp, "start.ini"));
    gb_test_write_params(&truth, gb_test_path(tmp, "truth.ini"));
    mkdir(gb_test_path(tmp, "bench"), 0755);
    unsigned seed = 12;
    for (int i = 0; i < NT; i++) {
        char p[4200];
        snprintf(p, sizeof p, "%s/bench/%s.h5", tmp, NAMES[i]);
        write_bench(&truth, RPM[i], p, &seed);
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

/* the worm orders on a multiple of 50 Hz: every 5th at 2400 rpm (40 Hz), every 10th at
 * 2100 rpm (35 Hz), up to S/2 */
static void check_line_orders(const gb_test_result *t, size_t step)
{
    assert_int_equal(t->n_line_orders, (S / 2) / step);
    for (size_t j = 0; j < t->n_line_orders; j++)
        assert_int_equal(t->line_orders[j], step * (j + 1));
}

static void test_truth_at_least_start(void **state)
{
    (void)state;
    gb_validation *start = validate("start", "50"), *truth = validate("truth", "50");
    gb_validation *raw = validate("truth", NULL);
    const size_t step[NT] = {5, 10};
    int lower_raw = 0;
    for (int i = 0; i < NT; i++) {
        const gb_test_result *ts = &start->tests[i], *tt = &truth->tests[i], *tr = &raw->tests[i];
        check_line_orders(ts, step[i]);
        check_line_orders(tt, step[i]);
        assert_int_equal(tr->n_line_orders, 0);
        assert_null(tr->line_orders);
        print_message("%s TE: start %.8f truth %.8f\n", NAMES[i], ts->te.correlation, tt->te.correlation);
        assert_true(tt->te.correlation >= ts->te.correlation);
        /* the encoders carry no pick-up: the TE's check 1 is the same with or without */
        assert_true(tt->te.correlation == tr->te.correlation);
        for (int k = 0; k < NPAIR; k++) {
            double cs = ts->pairs[k].shape.correlation, ct = tt->pairs[k].shape.correlation,
                   cr = tr->pairs[k].shape.correlation;
            print_message("%s %s: start %.8f truth %.8f truth, pick-up kept %.8f\n", NAMES[i],
                          BENCH_CH[k], cs, ct, cr);
            if (!(ct >= cs))
                fail_msg("%s %s: the truth's correlation %.8f is below the start's %.8f", NAMES[i],
                         BENCH_CH[k], ct, cs);
            /* the same force through the same chain, but for the start phase */
            if (!(ct > 0.9999))
                fail_msg("%s %s: the truth's correlation %.8f", NAMES[i], BENCH_CH[k], ct);
            lower_raw += cr < ct - 1e-3;
        }
    }
    /* the pick-up is there: kept, it spoils the truth's shapes */
    if (lower_raw < NT * NPAIR / 2)
        fail_msg("only %d of %d channel correlations lowered by the pick-up", lower_raw, NT * NPAIR);

    /* results.json says which orders were left out */
    json_t *doc = gb_validation_json(truth, 0, "gearbench test");
    assert_non_null(doc);
    json_t *c1 = json_object_get(json_array_get(json_object_get(doc, "tests"), 1), "check1");
    json_t *lo = json_object_get(c1, "line_orders");
    assert_int_equal(json_array_size(lo), (S / 2) / 10);
    assert_int_equal(json_integer_value(json_array_get(lo, 0)), 10);
    assert_close(json_number_value(json_object_get(json_object_get(doc, "campaign"), "line_frequency_hz")),
                 LINE_HZ, 0, 0);
    json_decref(doc);
    doc = gb_validation_json(raw, 0, "gearbench test");
    assert_null(json_object_get(json_object_get(json_array_get(json_object_get(doc, "tests"), 0), "check1"),
                                "line_orders"));
    json_decref(doc);
    destroy(start);
    destroy(truth);
    destroy(raw);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_truth_at_least_start),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
