/* The campaign file (docs/validate.md) and the output folder of a validation: every key
 * parsed with its line, paths resolved against the campaign's folder, defaults; every
 * mistake refused with GB_ECONFIG "FILE:LINE: ..." (or GB_ENOINPUT for a missing file)
 * naming the line it is on; test selection, --set; the output folder written in a
 * temporary place and moved into place, leaving nothing behind on failure. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"

#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/validate.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char *tmp;

static const char params_ini[] =
    "[gearbox]\nhand = right\nrotation = cw\nworm_starts = 1\ngear_teeth = 30\n"
    "pressure_angle_deg = 20\nworm_radius_mm = 16\ngear_radius_mm = 45.2\n"
    "[stiffness]\nmesh_constant_N_per_m = 2e8\n"
    "[simulation]\nworm_ppr = 25\ngear_ppr = 215\n";

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return -1;
    write_file(gb_test_path(tmp, "params.ini"), params_ini);
    mkdir(gb_test_path(tmp, "bench"), 0755);
    write_file(gb_test_path(tmp, "bench/a.h5"), "not really hdf5, only needs to exist");
    write_file(gb_test_path(tmp, "bench/b.h5"), "x");
    write_file(gb_test_path(tmp, "cal.h5"), "x");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static const char good[] =
    "; a campaign\n"                                  /* 1 */
    "[campaign]\n"                                    /* 2 */
    "name = demo run\n"                               /* 3 */
    "params = params.ini   ; beside the campaign\n"   /* 4 */
    "tach_worm = tw\n"                                /* 5 */
    "tach_gear = tg\n"                                /* 6 */
    "samples_per_rev = 512\n"                         /* 7 */
    "worm_ppr = 24\n"                                 /* 8 */
    "tape_calibration = cal.h5\n"                     /* 9 */
    "gear_tape_correction = yes\n"                    /* 10 */
    "sim_duration_s = 2.5\n"                          /* 11 */
    "pulses = refuse\n"                               /* 12 */
    "[tolerances]\n"                                  /* 13 */
    "te_correlation_min = 0.9\n"                      /* 14 */
    "normalized_difference_max = none\n"              /* 15 */
    "[pairs]\n"                                       /* 16 */
    "acc_worm_x = bearing_worm_x\n"                   /* 17 */
    "acc_worm_y = bearing_worm_y\n"                   /* 18 */
    "acc_gear_z = bearing_gear_z\n"                   /* 19 */
    "acc_torque = torque_worm\n"                      /* 20 */
    "[test 1200rpm_4Nm]\n"                            /* 21 */
    "recording = bench/a.h5\n"                        /* 22 */
    "worm_speed_rpm = 1200\n"                         /* 23 */
    "gear_torque_Nm = 4\n"                            /* 24 */
    "[test   second ]\n"                              /* 25 */
    "gear_torque_Nm = 12\n"                           /* 26 */
    "worm_speed_rpm = 1800.5\n"                       /* 27 */
    "recording = bench/b.h5\n";                       /* 28 */

static gb_campaign *load_text(const char *name, const char *text)
{
    const char *path = gb_test_path(tmp, name);
    write_file(path, text);
    return gb_campaign_load(path);
}

static void test_parse_everything(void **state)
{
    (void)state;
    gb_campaign *c = load_text("good.ini", good);
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    assert_string_equal(c->name, "demo run");
    assert_string_equal(c->description, "");
    assert_string_equal(c->params_path, gb_test_path(tmp, "params.ini"));
    assert_int_equal(c->params_line, 4);
    assert_string_equal(c->tach_worm, "tw");
    assert_string_equal(c->tach_gear, "tg");
    assert_int_equal(c->tach_worm_line, 5);
    assert_int_equal(c->samples_per_rev, 512);
    assert_int_equal(c->worm_ppr, 24);
    assert_int_equal(c->gear_ppr, 0);
    /* the model's worm tape follows the campaign's */
    assert_int_equal(c->params.worm_ppr, 24);
    assert_int_equal(c->params.gear_ppr, 215);
    assert_string_equal(c->tape_calibration, gb_test_path(tmp, "cal.h5"));
    assert_int_equal(c->tape_calibration_line, 9);
    assert_int_equal(c->gear_tape_correction, 1);
    assert_close(c->sim_duration_s, 2.5, 0, 0);
    assert_int_equal(c->pulses, GB_PULSES_REFUSE);
    assert_close(c->tol.te_correlation_min, 0.9, 0, 0);
    assert_int_equal(c->tolerance_line[0], 14);
    assert_true(isnan(c->tol.normalized_difference_max));
    assert_int_equal(c->tolerance_line[5], 15);
    /* untouched tolerances keep their defaults */
    gb_tolerances d;
    gb_tolerances_init(&d);
    assert_close(c->tol.te_nrmse_max, d.te_nrmse_max, 0, 0);
    assert_close(c->tol.trend_agreement_min, d.trend_agreement_min, 0, 0);
    assert_true(isnan(c->tol.channel_correlation_min));

    assert_int_equal(c->n_pairs, 4);
    assert_string_equal(c->pairs[0].bench, "acc_worm_x");
    assert_string_equal(c->pairs[0].model, "bearing_worm_x");
    assert_int_equal(c->pairs[0].line, 17);
    assert_int_equal(c->pairs[0].body, 0);
    assert_int_equal(c->pairs[0].direction, 'x');
    assert_int_equal(c->pairs[2].body, 1);
    assert_int_equal(c->pairs[2].direction, 'z');
    assert_int_equal(c->pairs[3].body, -1);
    assert_int_equal(c->pairs[3].direction, 0);

    assert_int_equal(c->n_tests, 2);
    const gb_campaign_test *t = &c->tests[0];
    assert_string_equal(t->name, "1200rpm_4Nm");
    assert_string_equal(t->recording, gb_test_path(tmp, "bench/a.h5"));
    assert_close(t->worm_speed_rpm, 1200, 0, 0);
    assert_close(t->gear_torque_Nm, 4, 0, 0);
    assert_int_equal(t->line, 21);
    assert_int_equal(t->recording_line, 22);
    assert_int_equal(t->speed_line, 23);
    assert_int_equal(t->torque_line, 24);
    t = &c->tests[1];
    assert_string_equal(t->name, "second");
    assert_close(t->worm_speed_rpm, 1800.5, 0, 0);
    assert_int_equal(t->line, 25);
    assert_int_equal(t->recording_line, 28);
    assert_int_equal(gb_campaign_check_inputs(c), GB_OK);
    gb_campaign_destroy(c);
    gb_campaign_destroy(NULL);
}

static void test_report_section(void **state)
{
    (void)state;
    gb_campaign *c = load_text("db.ini",
                               "[campaign]\nparams = params.ini\n[pairs]\nacc_worm_y = bearing_worm_y\n"
                               "[report]\nspectra = db\n"
                               "[test t]\nrecording = bench/a.h5\nworm_speed_rpm = 1200\n"
                               "gear_torque_Nm = 0\n");
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(c->spectra_db, 1);
    gb_campaign_destroy(c);
}

static void test_defaults(void **state)
{
    (void)state;
    gb_campaign *c = load_text("minimal.ini",
                               "[campaign]\nparams = params.ini\n[pairs]\nacc_worm_y = bearing_worm_y\n"
                               "[test t]\nrecording = bench/a.h5\nworm_speed_rpm = 1200\n"
                               "gear_torque_Nm = 0\n");
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    assert_string_equal(c->name, "minimal");   /* the file name without extension */
    assert_string_equal(c->tach_worm, "tach_worm");
    assert_string_equal(c->tach_gear, "tach_gear");
    assert_int_equal(c->tach_worm_line, 0);
    assert_int_equal(c->samples_per_rev, 1024);
    assert_null(c->tape_calibration);
    assert_int_equal(c->gear_tape_correction, 0);
    assert_true(isnan(c->sim_duration_s));
    assert_int_equal(c->pulses, GB_PULSES_REPAIR);
    assert_int_equal(c->spectra_db, 0);   /* [report] spectra = linear */
    gb_tolerances d;
    gb_tolerances_init(&d);
    assert_close(c->tol.te_correlation_min, 0.8, 0, 0);
    assert_close(c->tol.te_nrmse_max, 0.2, 0, 0);
    assert_close(c->tol.trend_agreement_min, 0.5, 0, 0);
    assert_close(c->tol.normalized_difference_max, 0.4, 0, 0);
    assert_close(c->tests[0].gear_torque_Nm, 0.0, 0, 0);
    gb_campaign_destroy(c);
}

/* A mistake on line `line`: GB_ECONFIG, "FILE:LINE: ..." holding `what`. */
static void expect_config(const char *text, int line, const char *what)
{
    gb_campaign *c = load_text("bad.ini", text);
    if (c != NULL) {
        gb_campaign_destroy(c);
        fail_msg("accepted a bad campaign (expected line %d: %s)", line, what);
    }
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    char prefix[4200];
    snprintf(prefix, sizeof prefix, "%s:%d: ", gb_test_path(tmp, "bad.ini"), line);
    const char *msg = gb_error_message();
    if (strncmp(msg, prefix, strlen(prefix)) != 0 || strstr(msg, what) == NULL)
        fail_msg("message '%s' does not start with '%s' or lacks '%s'", msg, prefix, what);
}

#define HEAD "[campaign]\nparams = params.ini\n[pairs]\nacc_worm_y = bearing_worm_y\n"
#define TEST "[test t]\nrecording = bench/a.h5\nworm_speed_rpm = 1200\ngear_torque_Nm = 4\n"

static void test_config_errors(void **state)
{
    (void)state;
    /* a test without speed: the line of its header */
    expect_config(HEAD "[test nospeed]\nrecording = bench/a.h5\ngear_torque_Nm = 4\n", 5,
                  "test 'nospeed' has no worm_speed_rpm");
    expect_config(HEAD "[test notorque]\nrecording = bench/a.h5\nworm_speed_rpm = 1200\n", 5,
                  "has no gear_torque_Nm");
    expect_config(HEAD TEST "[test empty]\n", 9, "test 'empty' has no recording");
    expect_config(HEAD TEST "[test t]\nrecording = bench/b.h5\n", 9, "test 't' is defined twice (first on line 5)");
    expect_config(HEAD "[test t]\nrecording = bench/a.h5\nworm_speed_rpm = fast\n", 7,
                  "worm_speed_rpm: 'fast' is not a speed");
    expect_config(HEAD "[test t]\nworm_speed_rpm = 0\n", 6, "is not a speed in (0, 1e6]");
    expect_config(HEAD "[test t]\ngear_torque_Nm = -1\n", 6, "gear_torque_Nm: '-1'");
    expect_config(HEAD "[test t]\nworm_speed_rpm = 1200\nworm_speed_rpm = 1300\n", 7,
                  "worm_speed_rpm is given twice (first on line 6)");
    expect_config(HEAD "[test t]\nspeed = 1200\n", 6, "unknown key 'speed'");
    expect_config(HEAD "[test ]\n", 5, "has no name");
    /* [campaign] keys */
    expect_config("[campaign]\nparams = params.ini\nsamples_per_rev = 1023\n", 3,
                  "samples_per_rev: '1023' is not an even integer");
    expect_config("[campaign]\nfoo = 1\n", 2, "unknown key 'foo' in [campaign]");
    expect_config("[campaign]\nname = a\nname = b\n", 3, "key 'name' is given twice (first on line 2)");
    expect_config("[campaign]\nworm_ppr = 0\n", 2, "worm_ppr: '0'");
    expect_config("[campaign]\ngear_tape_correction = maybe\n", 2, "is not yes or no");
    expect_config("[campaign]\npulses = ignore\n", 2, "pulses: 'ignore' is not repair or refuse");
    expect_config("[campaign]\nsim_duration_s = -1\n", 2, "sim_duration_s");
    /* tolerances */
    expect_config(HEAD "[tolerances]\nte_correlation_min = 2\n", 6, "te_correlation_min: '2'");
    expect_config(HEAD "[tolerances]\nte_nrmse_max = -0.1\n", 6, "te_nrmse_max");
    expect_config(HEAD "[tolerances]\nwhatever = 1\n", 6, "unknown tolerance 'whatever'");
    /* pairs */
    expect_config(HEAD "acc_worm_q = bearing_worm_q\n", 5, "the model has no channel 'bearing_worm_q'");
    expect_config(HEAD "acc_worm_y = bearing_worm_x\n", 5, "bench channel 'acc_worm_y' is paired twice (first on line 4)");
    expect_config(HEAD "tach_worm = theta_worm\n" TEST, 5, "'tach_worm' is a tach channel");
    /* [report] */
    expect_config(HEAD "[report]\nspectra = log\n", 6, "spectra: 'log' is not linear or db");
    expect_config(HEAD "[report]\ncolour = red\n", 6, "unknown key 'colour' in [report] (known: spectra)");
    expect_config(HEAD "[report]\nspectra = db\nspectra = db\n", 7, "key 'spectra' is given twice (first on line 6)");
    /* sections and syntax */
    expect_config(HEAD "[testing]\n", 5, "unknown section '[testing]'");
    expect_config(HEAD "[pairs]\n", 5, "section '[pairs]' appears twice (first on line 3)");
    expect_config("orphan = 1\n[campaign]\n", 1, "key 'orphan' before any section");
    expect_config(HEAD "this line has no equals sign\n", 5, "syntax error");
    /* whole-file checks: the line of the [pairs] header, or of the campaign's end */
    expect_config("[campaign]\nparams = params.ini\n[pairs]\n" TEST, 3, "no [pairs]");
    expect_config("[campaign]\ntach_worm = x\ntach_gear = x\n[pairs]\na = te\n" TEST, 3,
                  "tach_worm and tach_gear are both 'x'");
    /* the parameter file's own error, prefixed with the campaign line naming it */
    write_file(gb_test_path(tmp, "badparams.ini"), "[gearbox]\nhand = sideways\n");
    expect_config("[campaign]\nparams = badparams.ini\n[pairs]\na = te\n" TEST, 2, "badparams.ini:2:");
    /* a line longer than inih's buffer */
    char longline[600];
    memset(longline, 'a', sizeof longline);
    memcpy(longline, "[campaign]\nname = ", 18);
    longline[sizeof longline - 2] = '\n';
    longline[sizeof longline - 1] = '\0';
    expect_config(longline, 2, "line longer than");
}

/* The tach options of docs/tach.md as campaign keys, the analysed part of a test, and
 * "did you mean" for a misspelt key. */
static void test_tach_keys_and_spans(void **state)
{
    (void)state;
    gb_campaign *c = load_text("tach.ini",
                               "[campaign]\nparams = params.ini\nthreshold = -0.25\nhysteresis = 0.2\n"
                               "edges = falling\ntolerance = 0.45\nrepair_pulses = no\n"
                               "ppr_override = yes\ngear_ppr = 216\n"
                               "[pairs]\nacc_worm_y = bearing_worm_y\n"
                               "[test t]\nrecording = bench/a.h5\nworm_speed_rpm = 1200\n"
                               "gear_torque_Nm = 4\nfrom_s = 0.5\nto_s = 2.25\n"
                               "[test u]\nrecording = bench/b.h5\nworm_speed_rpm = 1200\n"
                               "gear_torque_Nm = 8\n");
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    assert_close(c->threshold, -0.25, 0, 0);
    assert_close(c->hysteresis, 0.2, 0, 0);
    assert_int_equal(c->falling, 1);
    assert_close(c->tolerance, 0.45, 0, 0);
    assert_int_equal(c->pulses, GB_PULSES_REFUSE);
    assert_int_equal(c->ppr_override, 1);
    assert_int_equal(c->gear_ppr, 216);
    assert_int_equal(c->gear_ppr_line, 9);
    assert_close(c->tests[0].from_s, 0.5, 0, 0);
    assert_close(c->tests[0].to_s, 2.25, 0, 0);
    assert_int_equal(c->tests[0].from_line, 16);
    assert_int_equal(c->tests[0].to_line, 17);
    assert_close(c->tests[1].from_s, 0.0, 0, 0);
    assert_true(isinf(c->tests[1].to_s));
    assert_int_equal(c->tests[1].from_line, 0);
    gb_campaign_destroy(c);
    /* defaults: as the CLI's */
    c = load_text("tachdef.ini", HEAD TEST);
    assert_non_null(c);
    assert_true(isnan(c->threshold));
    assert_close(c->hysteresis, 0.1, 0, 0);
    assert_close(c->tolerance, 0.35, 0, 0);
    assert_int_equal(c->falling, 0);
    assert_int_equal(c->ppr_override, 0);
    assert_int_equal(c->pulses, GB_PULSES_REPAIR);
    gb_campaign_destroy(c);

    expect_config("[campaign]\nhysteresis = 0.5\n", 2, "hysteresis: '0.5' is not a fraction in [0, 0.5)");
    expect_config("[campaign]\ntolerance = 0\n", 2, "tolerance: '0' is not a fraction in (0, 0.5)");
    expect_config("[campaign]\nedges = both\n", 2, "edges: 'both' is not rising or falling");
    expect_config("[campaign]\nthreshold = high\n", 2, "threshold: 'high' is not a number");
    expect_config("[campaign]\nppr_override = perhaps\n", 2, "ppr_override: 'perhaps' is not yes or no");
    expect_config("[campaign]\npulses = repair\nrepair_pulses = yes\n", 3,
                  "repair_pulses and pulses (line 2) say the same");
    expect_config(HEAD "[test t]\nfrom_s = -1\n", 6, "from_s: '-1' is not a time");
    expect_config(HEAD "[test t]\nfrom_s = 1\nfrom_s = 2\n", 7, "from_s is given twice (first on line 6)");
    expect_config(HEAD TEST "from_s = 3\nto_s = 2\n", 10, "test 't': from_s 3 is not before to_s 2");
    /* did you mean */
    expect_config("[campaign]\nrepair = yes\n", 2, "unknown key 'repair' in [campaign]: did you mean "
                  "'repair_pulses'?");
    expect_config("[campaign]\nhysterisis = 0.1\n", 2, "did you mean 'hysteresis'?");
    expect_config("[campaign]\nworm_pr = 25\n", 2, "did you mean 'worm_ppr'?");
    expect_config(HEAD "[test t]\nworm_speed = 1200\n", 6, "unknown key 'worm_speed': did you mean "
                  "'worm_speed_rpm'?");
    expect_config(HEAD "[test t]\nfrom = 1\n", 6, "did you mean 'from_s'?");
    expect_config(HEAD "[tolerances]\nte_corelation_min = 0.8\n", 6, "did you mean 'te_correlation_min'?");
    /* nothing near: no guess */
    gb_campaign *none = load_text("bad.ini", "[campaign]\nfoo = 1\n");
    assert_null(none);
    assert_null(strstr(gb_error_message(), "did you mean"));
}

static void test_input_errors(void **state)
{
    (void)state;
    gb_campaign *c = gb_campaign_load(gb_test_path(tmp, "does-not-exist.ini"));
    assert_null(c);
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "does-not-exist.ini"));
    assert_int_equal(gb_exit_code(gb_error_code()), 66);

    /* a missing parameter file is missing input, named with the campaign's line */
    c = load_text("noparams.ini", "[campaign]\nname = x\nparams = nowhere.ini\n[pairs]\na = te\n" TEST);
    assert_null(c);
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "noparams.ini:3: params: cannot open"));

    /* a missing recording is found before any work, with its line */
    c = load_text("norec.ini", HEAD TEST "[test gone]\nrecording = bench/gone.h5\nworm_speed_rpm = 1\n"
                               "gear_torque_Nm = 1\n");
    assert_non_null(c);
    assert_int_equal(gb_campaign_check_inputs(c), GB_ENOINPUT);
    char want[4300];
    snprintf(want, sizeof want, "%s:10: test 'gone': cannot open '%s'", gb_test_path(tmp, "norec.ini"),
             gb_test_path(tmp, "bench/gone.h5"));
    if (strstr(gb_error_message(), want) == NULL)
        fail_msg("'%s' lacks '%s'", gb_error_message(), want);
    /* and gb_validate_run refuses the same way */
    assert_null(gb_validate_run(c, NULL));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    gb_campaign_destroy(c);

    c = load_text("nocal.ini", "[campaign]\nparams = params.ini\ntape_calibration = nocal.h5\n[pairs]\n"
                               "a = te\n" TEST);
    assert_non_null(c);
    assert_int_equal(gb_campaign_check_inputs(c), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "nocal.ini:3: tape_calibration: cannot open"));
    gb_campaign_destroy(c);
}

static void test_select_and_set(void **state)
{
    (void)state;
    gb_campaign *c = load_text("good.ini", good);
    assert_non_null(c);
    const char *unknown[] = {"second", "third"};
    assert_int_equal(gb_campaign_select(c, unknown, 2), GB_ENOTFOUND);
    assert_non_null(strstr(gb_error_message(), "no test 'third' (tests: 1200rpm_4Nm, second)"));
    assert_int_equal(gb_exit_code(GB_ENOTFOUND), 64);
    const char *twice[] = {"second", "second"};
    assert_int_equal(gb_campaign_select(c, twice, 2), GB_EINVAL);
    assert_int_equal(gb_campaign_select(c, twice, 0), GB_EINVAL);
    assert_int_equal(c->n_tests, 2);
    const char *one[] = {"second"};
    assert_int_equal(gb_campaign_select(c, one, 1), GB_OK);
    assert_int_equal(c->n_tests, 1);
    assert_string_equal(c->tests[0].name, "second");
    assert_int_equal(c->tests[0].line, 25);

    assert_int_equal(gb_campaign_set(c, "friction.mu=0.07"), GB_OK);
    assert_close(c->params.mu, 0.07, 0, 0);
    assert_int_equal(gb_campaign_set(c, "friction.nu=1"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "--set 'friction.nu=1': "));
    assert_int_equal(gb_campaign_set(c, "damping.beta_s=fast"), GB_ECONFIG);
    gb_campaign_destroy(c);
}

static int count_entries(const char *dir, const char *prefix)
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

static void put(gb_output_dir *d, const char *name, const char *text)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", gb_output_dir_temp(d), name);
    write_file(path, text);
}

static void test_output_dir(void **state)
{
    (void)state;
    char *base = gb_test_tmpdir();
    assert_non_null(base);
    /* a new folder, with parents: the temporary folder becomes it */
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/deep/out", base);
    gb_output_dir *d = gb_output_dir_begin(dir);
    if (d == NULL)
        fail_msg("%s", gb_error_message());
    assert_non_null(strstr(gb_output_dir_temp(d), "/deep/out.tmp."));
    put(d, "results.json", "{}\n");
    assert_int_equal(count_entries(gb_test_path(base, "deep"), "out"), 1);   /* only the temp */
    assert_int_equal(access(gb_test_path(dir, "results.json"), F_OK), -1);   /* not yet */
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    assert_int_equal(access(gb_test_path(dir, "results.json"), F_OK), 0);
    assert_int_equal(count_entries(gb_test_path(base, "deep"), "out.tmp."), 0);

    /* an existing folder: our files replaced, the user's kept */
    write_file(gb_test_path(dir, "notes.txt"), "mine");
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    put(d, "results.json", "{\"new\": 1}\n");
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    FILE *f = fopen(gb_test_path(dir, "results.json"), "r");
    assert_non_null(f);
    char buf[64] = "";
    assert_non_null(fgets(buf, sizeof buf, f));
    fclose(f);
    assert_string_equal(buf, "{\"new\": 1}\n");
    assert_int_equal(access(gb_test_path(dir, "notes.txt"), F_OK), 0);
    assert_int_equal(count_entries(gb_test_path(base, "deep"), "out.tmp."), 0);

    /* abort leaves nothing */
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    put(d, "report.html", "<html>");
    gb_output_dir_abort(d);
    gb_output_dir_abort(NULL);
    assert_int_equal(count_entries(gb_test_path(base, "deep"), "out.tmp."), 0);
    assert_int_equal(access(gb_test_path(dir, "report.html"), F_OK), -1);

    /* a file where the folder should be, or under a file: cannot create, nothing made */
    write_file(gb_test_path(base, "plain"), "x");
    assert_null(gb_output_dir_begin(gb_test_path(base, "plain")));
    assert_int_equal(gb_error_code(), GB_ECANTCREAT);
    assert_int_equal(gb_exit_code(GB_ECANTCREAT), 73);
    assert_null(gb_output_dir_begin(gb_test_path(base, "plain/out")));
    assert_int_equal(gb_error_code(), GB_ECANTCREAT);
    assert_int_equal(count_entries(base, "plain"), 1);
    assert_null(gb_output_dir_begin(""));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_test_rmtree(base);
    free(base);
}

static void read_text(const char *path, char *buf, size_t size)
{
    FILE *f = fopen(path, "r");
    buf[0] = '\0';
    if (f == NULL)
        return;
    size_t n = fread(buf, 1, size - 1, f);
    buf[n] = '\0';
    fclose(f);
}

static ino_t inode(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0 ? st.st_ino : 0;
}

/* The commit protocol of docs/robustness.md, "Outputs and faults": one exchange, the
 * user's files carried as the same inodes, the lock, the leftovers of killed runs,
 * the linked fallback and its roll-back, and the refusals. */
static void test_output_dir_protocol(void **state)
{
    (void)state;
    char *base = gb_test_tmpdir();
    assert_non_null(base);
    char dir[4200], buf[256];
    snprintf(dir, sizeof dir, "%s/out", base);
    unsetenv("GEARBENCH_NO_RENAME_EXCHANGE");

    /* exchange: the folder itself is swapped; the user's file is the same inode */
    gb_output_dir *d = gb_output_dir_begin(dir);
    assert_non_null(d);
    put(d, "results.json", "old");
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    write_file(gb_test_path(dir, "notes.txt"), "mine");
    mkdir(gb_test_path(dir, "sub"), 0755);
    write_file(gb_test_path(dir, "sub/kept.txt"), "deep");
    ino_t dir_ino = inode(dir), notes_ino = inode(gb_test_path(dir, "notes.txt"));
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    put(d, "results.json", "new");
    read_text(gb_test_path(dir, "results.json"), buf, sizeof buf);
    assert_string_equal(buf, "old");   /* nothing changes before the commit */
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    read_text(gb_test_path(dir, "results.json"), buf, sizeof buf);
    assert_string_equal(buf, "new");
    assert_int_not_equal(inode(dir), dir_ino);
    assert_int_equal(inode(gb_test_path(dir, "notes.txt")), notes_ino);
    read_text(gb_test_path(dir, "sub/kept.txt"), buf, sizeof buf);
    assert_string_equal(buf, "deep");
    assert_int_equal(count_entries(base, "out.tmp."), 0);

    /* the lock: a second writer fails at once with GB_EBUSY (exit 75) */
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    assert_null(gb_output_dir_begin(dir));
    assert_int_equal(gb_error_code(), GB_EBUSY);
    assert_int_equal(gb_exit_code(GB_EBUSY), 75);
    assert_non_null(strstr(gb_error_message(), "another gearbench is writing"));
    assert_non_null(strstr(gb_error_message(), ".out.lock"));
    gb_output_dir_abort(d);
    d = gb_output_dir_begin(dir);   /* released */
    assert_non_null(d);

    /* SIGINT/SIGTERM: the handler's clean-up removes the temporary folder */
    char temp[4200];
    snprintf(temp, sizeof temp, "%s", gb_output_dir_temp(d));
    put(d, "a.csv", "1");
    gb_output_dir_cleanup_signal();
    assert_int_equal(access(temp, F_OK), -1);
    gb_output_dir_abort(d);

    /* leftovers of killed runs: ours by name and owner are removed, others kept */
    mkdir(gb_test_path(base, "out.tmp.Ab3dE9"), 0700);
    write_file(gb_test_path(base, "out.tmp.Ab3dE9/half.json"), "{");
    mkdir(gb_test_path(base, ".out.v.Zz0000"), 0755);
    mkdir(gb_test_path(base, "out.tmp.keep"), 0755);   /* not our pattern */
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    gb_output_dir_abort(d);
    assert_int_equal(access(gb_test_path(base, "out.tmp.Ab3dE9"), F_OK), -1);
    assert_int_equal(access(gb_test_path(base, ".out.v.Zz0000"), F_OK), -1);
    assert_int_equal(access(gb_test_path(base, "out.tmp.keep"), F_OK), 0);

    /* the fallback without RENAME_EXCHANGE: DIR becomes a link to a version folder */
    setenv("GEARBENCH_NO_RENAME_EXCHANGE", "1", 1);
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    put(d, "results.json", "v1");
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    char target[PATH_MAX];
    ssize_t n = readlink(dir, target, sizeof target - 1);
    assert_true(n > 0);
    target[n] = '\0';
    assert_int_equal(strncmp(target, ".out.v.", 7), 0);
    read_text(gb_test_path(dir, "results.json"), buf, sizeof buf);
    assert_string_equal(buf, "v1");
    read_text(gb_test_path(dir, "notes.txt"), buf, sizeof buf);
    assert_string_equal(buf, "mine");
    assert_int_equal(inode(gb_test_path(dir, "notes.txt")), notes_ino);
    d = gb_output_dir_begin(dir);   /* link to link */
    assert_non_null(d);
    put(d, "results.json", "v2");
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    read_text(gb_test_path(dir, "results.json"), buf, sizeof buf);
    assert_string_equal(buf, "v2");
    assert_int_equal(count_entries(base, ".out.v."), 1);   /* the old version is gone */
    assert_int_equal(count_entries(base, "out.tmp.Ab"), 0);

    /* a run killed while converting a folder (DIR moved to a version, link not yet
     * made): the next run links DIR to that version before anything else */
    unlink(dir);
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    read_text(gb_test_path(dir, "results.json"), buf, sizeof buf);
    assert_string_equal(buf, "v2");
    gb_output_dir_abort(d);

    /* exchange again: the link is replaced by a real folder, its version removed */
    unsetenv("GEARBENCH_NO_RENAME_EXCHANGE");
    d = gb_output_dir_begin(dir);
    assert_non_null(d);
    put(d, "results.json", "v3");
    assert_int_equal(gb_output_dir_commit(d), GB_OK);
    struct stat st;
    assert_int_equal(lstat(dir, &st), 0);
    assert_true(S_ISDIR(st.st_mode));
    assert_int_equal(count_entries(base, ".out.v."), 0);
    read_text(gb_test_path(dir, "notes.txt"), buf, sizeof buf);
    assert_string_equal(buf, "mine");

    /* refusals: a link elsewhere, a FIFO, the current folder */
    assert_int_equal(symlink(base, gb_test_path(base, "elsewhere")), 0);
    assert_null(gb_output_dir_begin(gb_test_path(base, "elsewhere")));
    assert_int_equal(gb_error_code(), GB_ECANTCREAT);
    assert_non_null(strstr(gb_error_message(), "is a symbolic link to"));
    assert_int_equal(mkfifo(gb_test_path(base, "fifo"), 0644), 0);
    assert_null(gb_output_dir_begin(gb_test_path(base, "fifo")));
    assert_int_equal(gb_error_code(), GB_ECANTCREAT);
    assert_non_null(strstr(gb_error_message(), "a FIFO, not a folder"));
    char cwd[PATH_MAX];
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(gb_test_path(dir, "sub")), 0);
    assert_null(gb_output_dir_begin(dir));   /* an ancestor of the current folder */
    assert_int_equal(gb_error_code(), GB_ECANTCREAT);
    assert_non_null(strstr(gb_error_message(), "holds the current folder"));
    assert_null(gb_output_dir_begin("."));
    assert_int_equal(chdir(cwd), 0);
    gb_test_rmtree(base);
    free(base);
}

/* A killed single-file write leaves ".NAME.tmp.PID.XXXXXX": the next open of NAME
 * removes it when PID is gone, never a live writer's. */
static void test_atomic_leftovers(void **state)
{
    (void)state;
    char *base = gb_test_tmpdir();
    assert_non_null(base);
    pid_t child = fork();
    if (child == 0)
        _exit(0);
    assert_true(child > 0);
    waitpid(child, NULL, 0);
    char dead[4200], live[4200], other[4200];
    snprintf(dead, sizeof dead, "%s/.x.json.tmp.%ld.Qw12Er", base, (long)child);
    snprintf(live, sizeof live, "%s/.x.json.tmp.%ld.Ty34Ui", base, (long)getpid());
    snprintf(other, sizeof other, "%s/.y.json.tmp.%ld.Op56As", base, (long)child);
    write_file(dead, "");
    write_file(live, "");
    write_file(other, "");
    gb_atomic_file *f = gb_atomic_open(gb_test_path(base, "x.json"));
    assert_non_null(f);
    assert_non_null(strstr(gb_atomic_temp_path(f), ".x.json.tmp."));
    fputs("{}", gb_atomic_stream(f));
    assert_int_equal(gb_atomic_commit(f), GB_OK);
    assert_int_equal(access(dead, F_OK), -1);
    assert_int_equal(access(live, F_OK), 0);
    assert_int_equal(access(other, F_OK), 0);   /* another file's */
    assert_int_equal(count_entries(base, ".x.json.tmp."), 1);
    gb_test_rmtree(base);
    free(base);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_everything),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_report_section),
        cmocka_unit_test(test_config_errors),
        cmocka_unit_test(test_tach_keys_and_spans),
        cmocka_unit_test(test_input_errors),
        cmocka_unit_test(test_select_and_set),
        cmocka_unit_test(test_output_dir),
        cmocka_unit_test(test_output_dir_protocol),
        cmocka_unit_test(test_atomic_leftovers),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
