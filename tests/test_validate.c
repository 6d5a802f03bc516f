/* Validation campaigns against known answers (docs/validate.md, paper section 5.2): a
 * "bench" that is a simulation of the same model (recorded with another settling time,
 * so another start phase, and renamed to bench channel names) must pass checks 1 and 2
 * nearly perfectly and show the paper's findings; a bench whose physics or channels
 * differ must show the expected degradation (friction on the elastic normal force makes
 * x the largest direction; a channel whose index falls with speed breaks its trend and
 * fails the run with GB_ECHECK after writing everything; an imperfect worm tape spoils
 * the TE until a calibration run corrects it). Parallel and serial runs agree bit for
 * bit. Bad inputs fail with their codes and leave no output. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"
#include "synth_signals.h"

#include "gearbench/error.h"
#include "gearbench/results.h"
#include "gearbench/bench.h"
#include "gearbench/chain.h"
#include "gearbench/validate.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The small campaign: three speeds at 4 N m and a second torque at the top speed, so
 * one series over speed (3 points) and one over torque (2 points). Speeds above the
 * paper's keep the recordings short: the gear tach needs a whole gear revolution. */
enum { NT = 4, S = 1000, WPPR = 25 };
static const double RPM[NT] = {1800, 2100, 2400, 2400};
static const double TORQUE[NT] = {4, 4, 4, 12};
static const char *const NAMES[NT] = {"1800rpm_4Nm", "2100rpm_4Nm", "2400rpm_4Nm", "2400rpm_12Nm"};
static const double BENCH_DURATION = 1.3, BENCH_SETTLE = 0.137, FS = 12800.0;

static const char *const BENCH_CH[6] = {"acc_worm_x", "acc_worm_y", "acc_worm_z",
                                        "acc_gear_x", "acc_gear_y", "acc_gear_z"};
static const char *const MODEL_CH[6] = {"bearing_worm_x", "bearing_worm_y", "bearing_worm_z",
                                        "bearing_gear_x", "bearing_gear_y", "bearing_gear_z"};

static char *tmp;
static gb_params base;                 /* the model of every campaign here */
static gb_recording *sims[NT];         /* the bench simulations, kept for variants */
static gb_validation *parallel_run;    /* from test_sim_as_bench, compared with a serial run */
static gb_campaign *parallel_campaign;

/* A smooth mesh stiffness with a mesh-order fluctuation: the excitation (paper Fig. 12). */

/* The parameters as an INI file (every key, file units), for the campaign to load. */

static gb_recording *simulate(const gb_params *p0, double rpm, double torque)
{
    gb_params p = *p0;
    p.worm_speed_rad_s = rpm * 2 * M_PI / 60;
    p.gear_torque_Nm = torque;
    p.settle_s = BENCH_SETTLE;
    p.duration_s = BENCH_DURATION;
    gb_recording *r = NULL;
    if (gb_simulate(&p, &r, NULL, NULL) != GB_OK)
        fail_msg("simulate: %s", gb_error_message());
    return r;
}

/* A bench recording from a simulation: tach channels kept (or tach_worm replaced),
 * bearing forces renamed to accelerometer names, channel k scaled by scale[k]. */
static void write_bench(const gb_recording *sim, const char *path, const double *scale,
                        const double *tach_worm, size_t n_tach, double nan_at)
{
    gb_recording *b = gb_recording_create();
    assert_non_null(b);
    gb_channel ch;
    assert_int_equal(gb_recording_get(sim, "tach_worm", &ch), GB_OK);
    assert_int_equal(gb_recording_add(b, "tach_worm", "V", ch.sample_rate, tach_worm ? tach_worm : ch.data,
                                      tach_worm ? n_tach : ch.length), GB_OK);
    assert_int_equal(gb_recording_set_ppr(b, 0, ch.ppr), GB_OK);
    assert_int_equal(gb_recording_get(sim, "tach_gear", &ch), GB_OK);
    assert_int_equal(gb_recording_add(b, "tach_gear", "V", ch.sample_rate, ch.data, ch.length), GB_OK);
    assert_int_equal(gb_recording_set_ppr(b, 1, ch.ppr), GB_OK);
    for (int k = 0; k < 6; k++) {
        assert_int_equal(gb_recording_get(sim, MODEL_CH[k], &ch), GB_OK);
        double *y = malloc(ch.length * sizeof *y);
        assert_non_null(y);
        for (size_t i = 0; i < ch.length; i++)
            y[i] = ch.data[i] * (scale ? scale[k] : 1.0);
        if (k == 1 && nan_at >= 0)
            y[(size_t)(nan_at * ch.sample_rate)] = NAN;
        assert_int_equal(gb_recording_add_owned(b, BENCH_CH[k], "m/s^2", ch.sample_rate, y, ch.length),
                         GB_OK);
    }
    /* the torque the bench says it ran at (its /meta torque_Nm), checked against the
     * declared one */
    double tq;
    assert_int_equal(gb_recording_get_meta_number(sim, "torque_Nm", &tq), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(b, "torque_Nm", tq), GB_OK);
    assert_int_equal(gb_recording_write(b, path, NULL), GB_OK);
    gb_recording_destroy(b);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* campaign NAME.ini over bench folder DIR with tests [mask], extra [campaign] lines */
static const char *write_campaign(const char *name, const char *dir, unsigned mask, const char *extra,
                                  const char *pairs_extra)
{
    static char path[4200];
    snprintf(path, sizeof path, "%s/%s.ini", tmp, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "[campaign]\nname = %s\nparams = params.ini\nsamples_per_rev = %d\n%s[pairs]\n", name, S,
            extra ? extra : "");
    for (int k = 0; k < 6; k++)
        fprintf(f, "%s = %s\n", BENCH_CH[k], MODEL_CH[k]);
    if (pairs_extra)
        fputs(pairs_extra, f);
    for (int i = 0; i < NT; i++)
        if (mask & (1u << i))
            fprintf(f, "[test %s]\nrecording = %s/%s.h5\nworm_speed_rpm = %g\ngear_torque_Nm = %g\n",
                    NAMES[i], dir, NAMES[i], RPM[i], TORQUE[i]);
    fclose(f);
    return path;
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
    base.duration_s = 0.5;   /* lengthened by the validation to cover a gear revolution */
    gb_test_write_params(&base, gb_test_path(tmp, "params.ini"));
    mkdir(gb_test_path(tmp, "bench"), 0755);
    for (int i = 0; i < NT; i++) {
        sims[i] = simulate(&base, RPM[i], TORQUE[i]);
        char p[4200];
        snprintf(p, sizeof p, "%s/bench/%s.h5", tmp, NAMES[i]);
        write_bench(sims[i], p, NULL, NULL, 0, -1);
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    for (int i = 0; i < NT; i++)
        gb_recording_destroy(sims[i]);
    gb_validation_destroy(parallel_run);
    gb_campaign_destroy(parallel_campaign);
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static gb_validation *run(gb_campaign *c, int jobs)
{
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    opt.jobs = jobs;
    gb_validation *v = gb_validate_run(c, &opt);
    if (v == NULL)
        fail_msg("validate: %s", gb_error_message());
    return v;
}

static void test_sim_as_bench(void **state)
{
    (void)state;
    gb_campaign *c = gb_campaign_load(write_campaign("same", "bench", 0xF, NULL, NULL));
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    gb_validation *v = run(c, 2);
    /* 3 TE metrics per test, and per series x pair the trend agreement and difference */
    assert_int_equal(v->n_tests, NT);
    assert_int_equal(v->n_series, 2);
    /* + the speed and torque checks of each test */
    assert_int_equal(v->checks, 5 * NT + 2 * 6 * 2);
    assert_int_equal(v->failed, 0);
    assert_true(v->pass);
    assert_null(v->tape_angles);
    for (int i = 0; i < NT; i++) {
        const gb_test_result *t = &v->tests[i];
        assert_string_equal(t->test->name, NAMES[i]);
        assert_true(t->pass);
        assert_close(t->exp.chain->mean_rpm, RPM[i], 0, 1e-6);
        assert_close(t->num.chain->mean_rpm, RPM[i], 0, 1e-6);
        /* the model long enough for a gear revolution: 1.1 gear rev + 2 worm rev + 0.05 s */
        assert_close(t->sim_duration_s, 1.1 * 30 * 60 / RPM[i] + 2 * 60 / RPM[i] + 0.05, 0, 1e-12);
        /* the same shape: only the pulse timing of another start phase differs */
        if (!(t->te.correlation > 0.999 && t->te.nrmse < 0.02))
            fail_msg("%s: TE correlation %.6f, nrmse %.4f", NAMES[i], t->te.correlation, t->te.nrmse);
        assert_close(t->te_magnitude_ratio, 1.0, 0, 0.02);
        /* both grids start on an edge of an ideal 25-stripe tape: the shift is a whole
         * number of stripes, to the sample or so the 4e-3 shape mismatch moves the
         * correlation peak */
        double stripes = t->te.shift_deg / (360.0 / WPPR);
        if (fabs(stripes - round(stripes)) * (double)S / WPPR > 2.0)
            fail_msg("%s: TE shift %.3f deg is %.2f stripes", NAMES[i], t->te.shift_deg, stripes);
        for (int k = 0; k < 6; k++) {
            const gb_pair_result *p = &t->pairs[k];
            /* the same force through the same chain: within the chain's 1e-4 accuracy
             * and the record's start phase */
            assert_close(p->index_exp, p->index_num, 0, 2e-3);
            assert_true(p->shape.correlation > 0.999);
            assert_int_equal(p->shape_pass, -1);   /* not judged by default */
        }
        /* the model's contributions: friction has no z component (docs/model.md) */
        assert_close(t->contrib.value[GB_BODY_GEAR][GB_DIR_Z][GB_CONTRIB_FRICTION].harmonics, 0.0, 1e-15, 0);
        assert_true(t->contrib.value[GB_BODY_GEAR][GB_DIR_X][GB_CONTRIB_FRICTION].harmonics > 0.0);
    }
    /* check 2: the series over speed at 4 N m and over torque at 2400 rpm */
    const gb_series_result *sp = &v->series[0], *tq = &v->series[1];
    assert_int_equal(sp->kind, GB_SERIES_SPEED);
    assert_close(sp->fixed, 4, 0, 0);
    assert_int_equal(sp->n, 3);
    assert_int_equal(sp->tests[0], 0);
    assert_int_equal(sp->tests[2], 2);
    assert_int_equal(tq->kind, GB_SERIES_TORQUE);
    assert_close(tq->fixed, 2400, 0, 0);
    assert_int_equal(tq->n, 2);
    assert_close(tq->x[0], 4, 0, 0);
    assert_close(tq->x[1], 12, 0, 0);
    for (int k = 0; k < 6; k++) {
        assert_close(sp->pairs[k].trend.agreement, 1.0, 0, 0);
        assert_true(sp->pairs[k].trend.max_difference < 2e-3);
        assert_close(sp->pairs[k].exp_n[2], 1.0, 0, 0);   /* the index rises: the max is last */
        assert_int_equal(sp->pairs[k].pass, 1);
        assert_close(tq->pairs[k].trend.agreement, 1.0, 0, 0);
    }
    /* the paper's findings on a model that is its own bench */
    assert_string_equal(v->findings[0].id, "index_rises_with_speed");
    assert_int_equal(v->findings[0].exp, GB_FINDING_HOLDS);
    assert_int_equal(v->findings[0].num, GB_FINDING_HOLDS);
    assert_non_null(strstr(v->findings[0].exp_detail, "6 of 6 channel series rise"));
    assert_string_equal(v->findings[1].id, "y_largest");
    assert_int_equal(v->findings[1].exp, GB_FINDING_HOLDS);
    assert_int_equal(v->findings[1].num, GB_FINDING_HOLDS);
    assert_non_null(strstr(v->findings[1].num_detail, "8 of 8 cases"));
    assert_string_equal(v->findings[2].id, "friction_x_not_z");
    assert_int_equal(v->findings[2].exp, GB_FINDING_UNKNOWN);
    assert_int_equal(v->findings[2].num, GB_FINDING_HOLDS);

    /* results.json holds the fixed keys of docs/validate.md */
    json_t *doc = gb_validation_json(v, 1, "gearbench test");
    assert_non_null(doc);
    assert_int_equal(json_integer_value(json_object_get(doc, "schema_version")), GB_RESULTS_SCHEMA_VERSION);
    json_t *t0 = json_array_get(json_object_get(doc, "tests"), 0);
    assert_string_equal(json_string_value(json_object_get(t0, "name")), NAMES[0]);
    assert_close(json_number_value(json_object_get(t0, "worm_speed_rpm")), RPM[0], 0, 0);
    assert_close(json_number_value(json_object_get(t0, "gear_torque_Nm")), TORQUE[0], 0, 0);
    json_t *te = json_object_get(json_object_get(t0, "check1"), "te");
    assert_close(json_number_value(json_object_get(te, "correlation")), v->tests[0].te.correlation, 0, 0);
    assert_close(json_number_value(json_object_get(te, "nrmse")), v->tests[0].te.nrmse, 0, 0);
    assert_close(json_number_value(json_object_get(te, "shift_deg")), v->tests[0].te.shift_deg, 0, 0);
    json_t *c2 = json_object_get(json_object_get(t0, "check2"), "acc_worm_y");
    assert_close(json_number_value(json_object_get(c2, "index_exp")), v->tests[0].pairs[1].index_exp, 0, 0);
    assert_close(json_number_value(json_object_get(c2, "index_num")), v->tests[0].pairs[1].index_num, 0, 0);
    json_t *tsa = json_object_get(json_object_get(json_object_get(json_object_get(t0, "experiment"),
                                                                  "channels"), "acc_worm_y"), "tsa");
    assert_int_equal(json_array_size(tsa), S);
    json_decref(doc);
    parallel_run = v;
    parallel_campaign = c;
}

static int same_doubles(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof *a) == 0;
}

/* serial = parallel, bit for bit: every TSA, index, metric and the results.json text */
static void test_serial_equals_parallel(void **state)
{
    (void)state;
    assert_non_null(parallel_run);
    gb_validation *v = run(parallel_campaign, 1);
    const gb_validation *w = parallel_run;
    assert_int_equal(v->jobs, 1);
    assert_int_equal(w->jobs, 2);
    for (int i = 0; i < NT; i++) {
        const gb_test_result *a = &v->tests[i], *b = &w->tests[i];
        assert_true(same_doubles(a->exp.te_tsa, b->exp.te_tsa, S));
        assert_true(same_doubles(a->num.te_tsa, b->num.te_tsa, S));
        assert_true(same_doubles(a->te_num_n, b->te_num_n, S));
        assert_true(memcmp(&a->te, &b->te, sizeof a->te) == 0);
        for (int k = 0; k < 6; k++) {
            assert_true(same_doubles(a->num.chain->channels[k].tsa, b->num.chain->channels[k].tsa, S));
            assert_true(same_doubles(a->exp.chain->channels[k].orders, b->exp.chain->channels[k].orders, S / 2));
            assert_true(memcmp(&a->pairs[k], &b->pairs[k], sizeof a->pairs[k]) == 0);
        }
        assert_true(memcmp(&a->contrib, &b->contrib, sizeof a->contrib) == 0);
    }
    json_t *ja = gb_validation_json(v, 1, "x"), *jb = gb_validation_json(w, 1, "x");
    char *sa = json_dumps(ja, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    char *sb = json_dumps(jb, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    assert_non_null(sa);
    assert_non_null(sb);
    assert_string_equal(sa, sb);
    free(sa);
    free(sb);
    json_decref(ja);
    json_decref(jb);
    gb_validation_destroy(v);
}

/* Friction on the elastic normal force (docs/model.md): on the bench, x becomes the largest
 * direction; the model (total normal force) keeps y largest; the TE is unchanged. */
static void test_elastic_friction_bench(void **state)
{
    (void)state;
    gb_params p = base;
    p.normal_force = GB_NORMAL_ELASTIC;
    mkdir(gb_test_path(tmp, "elastic"), 0755);
    for (int i = 2; i < 4; i++) {
        gb_recording *r = simulate(&p, RPM[i], TORQUE[i]);
        char path[4200];
        snprintf(path, sizeof path, "%s/elastic/%s.h5", tmp, NAMES[i]);
        write_bench(r, path, NULL, NULL, 0, -1);
        gb_recording_destroy(r);
    }
    gb_campaign *c = gb_campaign_load(write_campaign("elastic", "elastic", 0xC, NULL, NULL));
    assert_non_null(c);
    gb_validation *v = run(c, 0);
    assert_int_equal(v->findings[1].exp, GB_FINDING_FAILS);
    assert_int_equal(v->findings[1].num, GB_FINDING_HOLDS);
    assert_non_null(strstr(v->findings[1].exp_detail, "y is the largest in 0 of 4 cases"));
    assert_non_null(strstr(v->findings[1].exp_detail, "x largest"));
    for (int i = 0; i < 2; i++) {
        const gb_test_result *t = &v->tests[i];
        assert_true(t->pairs[0].index_exp > t->pairs[1].index_exp);   /* bench: x > y */
        assert_true(t->pairs[0].index_num < t->pairs[1].index_num);   /* model: y > x */
        assert_true(t->te.correlation > 0.99);
    }
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

static int count_prefix(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    if (d == NULL)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

/* A bench channel whose index falls with speed: its speed trend disagrees, the run
 * fails with GB_ECHECK after writing every output, and the finding on speed fails on
 * the experiment only. */
static void test_altered_channel_fails_after_writing(void **state)
{
    (void)state;
    mkdir(gb_test_path(tmp, "altered"), 0755);
    for (int i = 0; i < NT; i++) {
        double scale[6] = {1, 1, 1, 1, 1, 1};
        /* the mesh-order force grows slower than speed^3 here: this makes it fall */
        scale[1] = pow(RPM[0] / RPM[i], 3);
        char path[4200];
        snprintf(path, sizeof path, "%s/altered/%s.h5", tmp, NAMES[i]);
        write_bench(sims[i], path, scale, NULL, 0, -1);
    }
    gb_campaign *c = gb_campaign_load(write_campaign("altered", "altered", 0xF, NULL, NULL));
    assert_non_null(c);
    char out[4200];
    snprintf(out, sizeof out, "%s/out-altered", tmp);
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    opt.tool_version = "gearbench test";
    gb_validation *v = NULL;
    int rc = gb_validate_to_dir(c, out, &opt, &v);
    assert_int_equal(rc, GB_ECHECK);
    assert_int_equal(gb_exit_code(rc), 1);
    assert_non_null(strstr(gb_error_message(), "checks failed their tolerances"));
    assert_non_null(v);
    assert_false(v->pass);
    const gb_series_pair *sp = &v->series[0].pairs[1];
    assert_int_equal(sp->trend.exp_rising, 0);
    assert_int_equal(sp->trend.num_rising, 1);
    assert_close(sp->trend.agreement, 0.0, 0, 0);
    assert_int_equal(sp->agreement_pass, 0);
    assert_int_equal(v->series[0].pairs[0].pass, 1);   /* the other channels still agree */
    /* a constant factor per test does not change the TE or the torque trend shape */
    assert_int_equal(v->failed, 2);   /* agreement and normalised difference of acc_worm_y */
    assert_int_equal(v->findings[0].exp, GB_FINDING_FAILS);
    assert_int_equal(v->findings[0].num, GB_FINDING_HOLDS);
    assert_non_null(strstr(v->findings[0].exp_detail, "5 of 6 channel series rise"));
    assert_non_null(strstr(v->findings[0].exp_detail, "acc_worm_y at 4 N m"));
    /* everything was written, nothing temporary is left */
    const char *files[] = {"results.json", "report.html", "tests.csv", "check2.csv", "trends.csv",
                           "te_tsa.csv"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
        if (access(gb_test_path(out, files[i]), R_OK) != 0)
            fail_msg("missing %s", files[i]);
    assert_int_equal(count_prefix(tmp, "out-altered.tmp."), 0);
    json_error_t je;
    json_t *doc = json_load_file(gb_test_path(out, "results.json"), 0, &je);
    assert_non_null(doc);
    assert_false(json_is_true(json_object_get(json_object_get(doc, "summary"), "pass")));
    assert_int_equal(json_integer_value(json_object_get(json_object_get(doc, "summary"), "failed")), 2);
    json_decref(doc);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* A worm tape with stripe errors (Resor et al.): uncorrected, its angle errors enter
 * the TE through C2 R_g Z_w / Z_g (1.4e-3 m/rad) and a few mrad of stripe error dwarf
 * the model's TE of ~1e-7 m, so the TE magnitude check fails (the shape hardly tells:
 * with a one-start worm both are dominated by the first worm order); with a calibration
 * run on the same tape the TE is back, in shape and magnitude. */
static void test_tape_calibration(void **state)
{
    (void)state;
    double tape[WPPR];
    gb_test_tape(WPPR, 7, -0.03, 5e-3, 42, tape);
    mkdir(gb_test_path(tmp, "tape"), 0755);
    /* re-record the worm tape of a bench run and of an unloaded calibration run */
    gb_params pc = base;
    gb_recording *cal = simulate(&pc, 2100, 0.5);
    const gb_recording *runs[2] = {sims[1], cal};
    const char *paths[2] = {"tape/2100rpm_4Nm.h5", "tape/calibration.h5"};
    for (int r = 0; r < 2; r++) {
        gb_channel th, tw;
        assert_int_equal(gb_recording_get(runs[r], "theta_worm", &th), GB_OK);
        assert_int_equal(gb_recording_get(runs[r], "tach_worm", &tw), GB_OK);
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, WPPR);
        so.stripe_angles = tape;
        so.phase = 0.3 + r;   /* another stripe first in each record */
        double *x = malloc(tw.length * sizeof *x);
        assert_non_null(x);
        assert_int_equal(gb_pulse_synthesize(th.data, th.length, th.sample_rate, x, tw.length,
                                             tw.sample_rate, &so, NULL, NULL), GB_OK);
        write_bench(runs[r], gb_test_path(tmp, paths[r]), NULL, x, tw.length, -1);
        free(x);
    }
    gb_recording_destroy(cal);
    gb_campaign *c = gb_campaign_load(write_campaign("tape", "tape", 0x2, NULL, NULL));
    assert_non_null(c);
    gb_validation *v = run(c, 1);
    const double uncorrected = v->tests[0].te_magnitude_ratio;
    if (!(uncorrected > 10.0))
        fail_msg("uncorrected TE magnitude ratio %.3g", uncorrected);
    assert_int_equal(v->tests[0].te_magnitude_pass, 0);
    assert_false(v->pass);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);

    c = gb_campaign_load(write_campaign("tape-cal", "tape", 0x2, "tape_calibration = tape/calibration.h5\n", NULL));
    assert_non_null(c);
    v = run(c, 1);
    assert_non_null(v->tape_angles);
    assert_int_equal(v->tape_ppr, WPPR);
    /* the calibration recovered the stripe widths (errors 1.3e-3 rad rms, the butt joint
     * 7.5e-3 rad) to a tenth of the largest: what is left is the anti-alias filter's
     * ringing between unequal stripes, which the bench run at that speed shares. Its
     * stripe 0 is some stripe o of the true tape. */
    double err_max = 0.0;
    for (int k = 0; k < WPPR; k++)
        err_max = fmax(err_max, fabs((k + 1 < WPPR ? tape[k + 1] : 2 * M_PI) - tape[k] - 2 * M_PI / WPPR));
    double best = INFINITY;
    for (int o = 0; o < WPPR; o++) {
        double worst = 0.0;
        for (int k = 0; k < WPPR; k++) {
            int j = (k + o) % WPPR;
            double w_true = (j + 1 < WPPR ? tape[j + 1] : 2 * M_PI) - tape[j];
            double w_cal = (k + 1 < WPPR ? v->tape_angles[k + 1] : 2 * M_PI) - v->tape_angles[k];
            worst = fmax(worst, fabs(w_cal - w_true));
        }
        best = fmin(best, worst);
    }
    if (!(best < 0.1 * err_max))
        fail_msg("calibrated stripe widths are off by up to %.3g rad (stripe errors up to %.3g rad)", best,
                 err_max);
    if (!(v->tests[0].te.correlation > 0.999 && fabs(v->tests[0].te_magnitude_ratio - 1.0) < 0.05))
        fail_msg("calibrated TE correlation %.4f, magnitude ratio %.4f (uncorrected %.3g)",
                 v->tests[0].te.correlation, v->tests[0].te_magnitude_ratio, uncorrected);
    assert_true(v->pass);
    json_t *doc = gb_validation_json(v, 0, NULL);
    assert_string_equal(json_string_value(json_object_get(json_object_get(doc, "campaign"), "worm_tape")),
                        "calibrated");
    json_decref(doc);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* Bad inputs: the right code, the campaign line, and no output at all. */
static void test_failures_leave_nothing(void **state)
{
    (void)state;
    char out[4200];
    snprintf(out, sizeof out, "%s/out-bad", tmp);
    /* a channel that is not in the recordings: the [pairs] line */
    gb_campaign *c = gb_campaign_load(write_campaign("nochan", "bench", 0x1, NULL, "acc_worm_q = te\n"));
    assert_non_null(c);
    assert_int_equal(gb_validate_to_dir(c, out, NULL, NULL), GB_ECONFIG);
    char want[4300];
    snprintf(want, sizeof want, "%s/nochan.ini:12: test '%s': channel 'acc_worm_q' ([pairs]) is not in "
             "the recording", tmp, NAMES[0]);
    if (strstr(gb_error_message(), want) == NULL)
        fail_msg("'%s' lacks '%s'", gb_error_message(), want);
    assert_int_equal(gb_exit_code(GB_ECONFIG), 78);
    assert_int_equal(access(out, F_OK), -1);
    assert_int_equal(count_prefix(tmp, "out-bad"), 0);
    gb_campaign_destroy(c);

    /* a NaN in a bench channel: bad data, named with the test and the file */
    mkdir(gb_test_path(tmp, "nan"), 0755);
    write_bench(sims[0], gb_test_path(tmp, "nan/1800rpm_4Nm.h5"), NULL, NULL, 0, 0.5);
    c = gb_campaign_load(write_campaign("nan", "nan", 0x1, NULL, NULL));
    assert_non_null(c);
    assert_int_equal(gb_validate_to_dir(c, out, NULL, NULL), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "test '1800rpm_4Nm': bench recording"));
    if (strstr(gb_error_message(), "acc_worm_y") == NULL || strstr(gb_error_message(), "NaN at sample 6400") == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(access(out, F_OK), -1);
    assert_int_equal(count_prefix(tmp, "out-bad"), 0);

    /* an output folder that cannot be created: refused before any work */
    write_file(gb_test_path(tmp, "a-file"), "x");
    snprintf(out, sizeof out, "%s/a-file/out", tmp);
    assert_int_equal(gb_validate_to_dir(c, out, NULL, NULL), GB_ECANTCREAT);
    assert_int_equal(gb_exit_code(GB_ECANTCREAT), 73);
    gb_campaign_destroy(c);

}

static int cancel_at_start(double fraction, void *user)
{
    int *calls = user;
    (*calls)++;
    return fraction >= 0.0;
}

static void test_cancel(void **state)
{
    (void)state;
    gb_campaign *c = gb_campaign_load(write_campaign("cancel", "bench", 0x3, NULL, NULL));
    assert_non_null(c);
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    int calls = 0;
    opt.progress = cancel_at_start;
    opt.progress_user = &calls;
    assert_null(gb_validate_run(c, &opt));
    assert_int_equal(gb_error_code(), GB_ECANCELLED);
    assert_string_equal(gb_error_message(), "cancelled");
    assert_int_equal(calls, 1);
    gb_campaign_destroy(c);
}

/* cancelled after the first of two tests (one thread): GB_ECANCELLED as at the start,
 * not a usage error, and the second test is never run */
static int cancel_after_first(double fraction, void *user)
{
    int *calls = user;
    (*calls)++;
    return fraction > 0.0;
}

static void test_cancel_midway(void **state)
{
    (void)state;
    gb_campaign *c = gb_campaign_load(write_campaign("cancel-midway", "bench", 0x3, NULL, NULL));
    assert_non_null(c);
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    int calls = 0;
    opt.jobs = 1;
    opt.progress = cancel_after_first;
    opt.progress_user = &calls;
    assert_null(gb_validate_run(c, &opt));
    assert_int_equal(gb_error_code(), GB_ECANCELLED);
    assert_string_equal(gb_error_message(), "cancelled");
    assert_int_equal(calls, 2);
    gb_campaign_destroy(c);
}

/* The declared speed is checked against the recording: the 1800 rpm bench declared at
 * 1500 rpm fails its test with both numbers (the run fails with GB_ECHECK after writing
 * everything); within 2 % passes, beyond 2 % fails. */
static void test_declared_speed_checked(void **state)
{
    (void)state;
    const double declared[3] = {1500.0, 1800.0 / 1.019, 1800.0 / 1.021};
    for (int k = 0; k < 3; k++) {
        char ini[4200], text[8192];
        snprintf(ini, sizeof ini, "%s/speed%d.ini", tmp, k);
        int n = snprintf(text, sizeof text, "[campaign]\nname = speed\nparams = params.ini\n"
                         "samples_per_rev = %d\n[pairs]\n", S);
        for (int j = 0; j < 6; j++)
            n += snprintf(text + n, sizeof text - (size_t)n, "%s = %s\n", BENCH_CH[j], MODEL_CH[j]);
        snprintf(text + n, sizeof text - (size_t)n,
                 "[test wrong]\nrecording = bench/%s.h5\nworm_speed_rpm = %.10g\ngear_torque_Nm = 4\n"
                 "[test right]\nrecording = bench/%s.h5\nworm_speed_rpm = 2100\ngear_torque_Nm = 4\n",
                 NAMES[0], declared[k], NAMES[1]);
        write_file(ini, text);
        gb_campaign *c = gb_campaign_load(ini);
        if (c == NULL)
            fail_msg("%s", gb_error_message());
        char out[4200];
        snprintf(out, sizeof out, "%s/speed_out%d", tmp, k);
        gb_validate_options opt;
        gb_validate_options_init(&opt);
        opt.write_report = 0;
        gb_validation *v = NULL;
        int rc = gb_validate_to_dir(c, out, &opt, &v);
        assert_non_null(v);
        const gb_test_result *w = &v->tests[0], *r = &v->tests[1];
        /* the simulated bench turns at its 1800 rpm */
        assert_close(w->measured_rpm, 1800.0, 0, 1e-3);
        assert_close(r->measured_rpm, 2100.0, 0, 1e-3);
        assert_int_equal(r->speed_pass, 1);
        if (k == 1) {
            assert_int_equal(w->speed_pass, 1);
            assert_string_equal(w->speed_note, "");
        } else {
            assert_int_equal(rc, GB_ECHECK);
            assert_int_equal(w->speed_pass, 0);
            assert_int_equal(w->pass, 0);
            char want[64];
            snprintf(want, sizeof want, "worm_speed_rpm = %g", w->test->worm_speed_rpm);
            assert_non_null(strstr(w->speed_note, want));
            assert_non_null(strstr(w->speed_note, "measures 1800.00 rpm"));
            if (k == 0) {   /* the line of the declared speed, and the deviation */
                assert_non_null(strstr(w->speed_note, "speed0.ini:14)"));
                assert_non_null(strstr(w->speed_note, "(+20.0 %, more than 2 %)"));
            }
            /* results.json carries both numbers */
            json_t *doc = gb_validation_json(v, 0, "gearbench test");
            json_t *sc = json_object_get(json_array_get(json_object_get(doc, "tests"), 0), "speed_check");
            assert_close(json_number_value(json_object_get(sc, "declared_rpm")), w->test->worm_speed_rpm, 0, 0);
            assert_close(json_number_value(json_object_get(sc, "measured_rpm")), w->measured_rpm, 0, 0);
            assert_true(json_is_false(json_object_get(sc, "pass")));
            assert_non_null(strstr(json_string_value(json_object_get(sc, "message")), "measures 1800.00 rpm"));
            json_decref(doc);
        }
        gb_validation_destroy(v);
        gb_campaign_destroy(c);
    }
}

/* A declared torque is compared with the recording's /meta torque_Nm (the simulated
 * bench says 4 N m): within max(5 % of the declared torque, 0.2 N m) passes, beyond
 * fails its test with both numbers (in the note, results.json and tests.csv) and the
 * run with GB_ECHECK; with both tolerances none it is not judged. */
static void test_declared_torque_checked(void **state)
{
    (void)state;
    const char *extra[2] = {"", "[tolerances]\ntorque_deviation_max = none\ntorque_deviation_floor_Nm = none\n"};
    for (int k = 0; k < 2; k++) {
        char ini[4200], text[8192];
        snprintf(ini, sizeof ini, "%s/torque%d.ini", tmp, k);
        int n = snprintf(text, sizeof text, "[campaign]\nname = torque\nparams = params.ini\n"
                         "samples_per_rev = %d\n%s[pairs]\n", S, extra[k]);
        for (int j = 0; j < 6; j++)
            n += snprintf(text + n, sizeof text - (size_t)n, "%s = %s\n", BENCH_CH[j], MODEL_CH[j]);
        if (k == 0)
            snprintf(text + n, sizeof text - (size_t)n,
                     "[test near]\nrecording = bench/%s.h5\nworm_speed_rpm = 1800\ngear_torque_Nm = 3.85\n"
                     "[test over]\nrecording = bench/%s.h5\nworm_speed_rpm = 1800\ngear_torque_Nm = 4.25\n"
                     "[test wrong]\nrecording = bench/%s.h5\nworm_speed_rpm = 1800\ngear_torque_Nm = 8\n",
                     NAMES[0], NAMES[0], NAMES[0]);
        else
            snprintf(text + n, sizeof text - (size_t)n,
                     "[test wrong]\nrecording = bench/%s.h5\nworm_speed_rpm = 1800\ngear_torque_Nm = 8\n",
                     NAMES[0]);
        write_file(ini, text);
        gb_campaign *c = gb_campaign_load(ini);
        if (c == NULL)
            fail_msg("%s", gb_error_message());
        char out[4200];
        snprintf(out, sizeof out, "%s/torque_out%d", tmp, k);
        gb_validate_options opt;
        gb_validate_options_init(&opt);
        opt.write_report = k == 0;
        gb_validation *v = NULL;
        int rc = gb_validate_to_dir(c, out, &opt, &v);
        assert_non_null(v);
        if (k == 1) {
            assert_close(v->tests[0].recorded_torque_Nm, 4.0, 0, 0);
            assert_int_equal(v->tests[0].torque_pass, -1);
            assert_true(isnan(v->tests[0].torque_tolerance_Nm));
            gb_validation_destroy(v);
            gb_campaign_destroy(c);
            continue;
        }
        assert_int_equal(rc, GB_ECHECK);
        const gb_test_result *near = &v->tests[0], *over = &v->tests[1], *wrong = &v->tests[2];
        for (int i = 0; i < 3; i++)
            assert_close(v->tests[i].recorded_torque_Nm, 4.0, 0, 0);
        assert_close(near->torque_tolerance_Nm, 0.2, 0, 1e-15);          /* the floor */
        assert_close(over->torque_tolerance_Nm, 0.05 * 4.25, 0, 1e-15);  /* 5 % */
        assert_close(wrong->torque_tolerance_Nm, 0.4, 0, 1e-15);
        assert_int_equal(near->torque_pass, 1);
        assert_string_equal(near->torque_note, "");
        assert_int_equal(over->torque_pass, 0);
        assert_int_equal(wrong->torque_pass, 0);
        assert_int_equal(wrong->pass, 0);
        assert_int_equal(over->pass, 0);
        char want[4400];
        snprintf(want, sizeof want, "declared gear_torque_Nm = 8 (%s:23) but the recording's /meta "
                 "torque_Nm is 4 (-4 N m, more than 0.4 N m): correct gear_torque_Nm or the recording", ini);
        if (strcmp(wrong->torque_note, want) != 0)
            fail_msg("'%s' is not '%s'", wrong->torque_note, want);
        json_t *doc = gb_validation_json(v, 0, "gearbench test");
        json_t *tc = json_object_get(json_array_get(json_object_get(doc, "tests"), 2), "torque_check");
        assert_close(json_number_value(json_object_get(tc, "declared_Nm")), 8.0, 0, 0);
        assert_close(json_number_value(json_object_get(tc, "recorded_Nm")), 4.0, 0, 0);
        assert_close(json_number_value(json_object_get(tc, "deviation_Nm")), -4.0, 0, 0);
        assert_close(json_number_value(json_object_get(tc, "tolerance_Nm")), 0.4, 0, 1e-15);
        assert_true(json_is_false(json_object_get(tc, "pass")));
        assert_string_equal(json_string_value(json_object_get(tc, "message")), want);
        tc = json_object_get(json_array_get(json_object_get(doc, "tests"), 0), "torque_check");
        assert_true(json_is_true(json_object_get(tc, "pass")));
        assert_null(json_object_get(tc, "message"));
        json_t *tol = json_object_get(doc, "tolerances");
        assert_close(json_number_value(json_object_get(tol, "torque_deviation_max")), 0.05, 0, 0);
        assert_close(json_number_value(json_object_get(tol, "torque_deviation_floor_Nm")), 0.2, 0, 0);
        json_decref(doc);
        /* tests.csv: recorded_torque_Nm and torque_pass after speed_pass */
        char csv[4400];
        snprintf(csv, sizeof csv, "%s/tests.csv", out);
        FILE *f = fopen(csv, "r");
        assert_non_null(f);
        char line[8192];
        assert_non_null(fgets(line, sizeof line, f));
        assert_non_null(strstr(line, ",speed_pass,recorded_torque_Nm,torque_pass,"));
        fclose(f);
        /* the report lists the two tests with both numbers */
        snprintf(csv, sizeof csv, "%s/report.html", out);
        f = fopen(csv, "r");
        assert_non_null(f);
        static char html[1 << 22];
        size_t got = fread(html, 1, sizeof html - 1, f);
        html[got] = '\0';
        fclose(f);
        assert_non_null(strstr(html, "Tests whose bench recording was made at another torque"));
        assert_non_null(strstr(html, "the recording&#39;s /meta torque_Nm is 4"));   /* escaped */
        gb_validation_destroy(v);
        gb_campaign_destroy(c);
    }
}

/* The shipped campaign's declared speeds are those of its recordings. */
static void test_shipped_campaign_speeds(void **state)
{
    (void)state;
    char ini[4200];
    snprintf(ini, sizeof ini, "%s/datasets/campaign/campaign.ini", gb_test_source_dir());
    gb_campaign *c = gb_campaign_load(ini);
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    const char *sel[3] = {"1200rpm_4Nm", "1800rpm_8Nm", "2100rpm_12Nm"};
    assert_int_equal(gb_campaign_select(c, sel, 3), GB_OK);
    gb_validation *v = run(c, 2);
    const double rpm[3] = {1200, 1800, 2100};
    for (int i = 0; i < 3; i++) {
        assert_int_equal(v->tests[i].speed_pass, 1);
        assert_true(fabs(v->tests[i].measured_rpm / rpm[i] - 1.0) < 0.005);
    }
    assert_int_equal(v->pass, 1);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* A worm_ppr the bench channel's attribute contradicts is a campaign error naming its
 * line, unless ppr_override = yes. */
static void test_ppr_contradiction(void **state)
{
    (void)state;
    gb_campaign *c = gb_campaign_load(write_campaign("ppr24", "bench", 0x1, "worm_ppr = 24\n", NULL));
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    assert_null(gb_validate_run(c, &opt));
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    char want[4400];
    snprintf(want, sizeof want, "test '%s': %s:5: channel 'tach_worm' has ppr 25 in the file; "
             "worm_ppr = 24 contradicts it: set ppr_override = yes to use 24", NAMES[0], c->path);
    if (strcmp(gb_error_message(), want) != 0)
        fail_msg("'%s' is not '%s'", gb_error_message(), want);
    gb_campaign_destroy(c);
    /* with the override the campaign's 24 is used: the 25-stripe tape then turns at
     * 25/24 of its speed, which the speed check catches */
    c = gb_campaign_load(write_campaign("ppr24o", "bench", 0x1, "worm_ppr = 24\nppr_override = yes\n", NULL));
    assert_non_null(c);
    gb_validation *v = gb_validate_run(c, &opt);
    if (v == NULL)
        fail_msg("%s", gb_error_message());
    assert_close(v->tests[0].measured_rpm, RPM[0] * 25.0 / 24.0, 0, 1e-3);
    assert_int_equal(v->tests[0].speed_pass, 0);
    assert_int_equal(v->pass, 0);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

/* A test's from_s/to_s: only the bench revolutions within them (the chain's from_s/to_s). */
static void test_test_span(void **state)
{
    (void)state;
    char ini[4200], text[8192];
    snprintf(ini, sizeof ini, "%s/span.ini", tmp);
    int n = snprintf(text, sizeof text, "[campaign]\nname = span\nparams = params.ini\n"
                     "samples_per_rev = %d\n[pairs]\n", S);
    for (int j = 0; j < 6; j++)
        n += snprintf(text + n, sizeof text - (size_t)n, "%s = %s\n", BENCH_CH[j], MODEL_CH[j]);
    snprintf(text + n, sizeof text - (size_t)n,
             "[test part]\nrecording = bench/%s.h5\nworm_speed_rpm = 1800\ngear_torque_Nm = 4\n"
             "from_s = 0.3\nto_s = 1.1\n", NAMES[0]);
    write_file(ini, text);
    gb_campaign *c = gb_campaign_load(ini);
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    gb_validation *v = gb_validate_run(c, &opt);
    if (v == NULL)
        fail_msg("%s", gb_error_message());
    const gb_chain_result *cr = v->tests[0].exp.chain;
    assert_true(cr->first_edge_s >= 0.3 && cr->last_edge_s <= 1.1);
    /* 0.8 s at 1800 rpm: 24 revolutions, less the partial ones at either end */
    assert_true(cr->revolutions >= 22 && cr->revolutions <= 24);
    assert_true(cr->t_query[0] >= 0.3 && cr->t_query[cr->revolutions * S - 1] <= 1.1);
    assert_int_equal(v->tests[0].speed_pass, 1);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sim_as_bench),
        cmocka_unit_test(test_serial_equals_parallel),
        cmocka_unit_test(test_elastic_friction_bench),
        cmocka_unit_test(test_altered_channel_fails_after_writing),
        cmocka_unit_test(test_tape_calibration),
        cmocka_unit_test(test_failures_leave_nothing),
        cmocka_unit_test(test_cancel),
        cmocka_unit_test(test_cancel_midway),
        cmocka_unit_test(test_declared_speed_checked),
        cmocka_unit_test(test_declared_torque_checked),
        cmocka_unit_test(test_shipped_campaign_speeds),
        cmocka_unit_test(test_ppr_contradiction),
        cmocka_unit_test(test_test_span),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
