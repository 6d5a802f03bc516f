/* `gearbench synth`: write the synthetic bench campaign (gearbench/synth.h) — the seeded
 * generator of datasets/campaign/: the LP model's true gearbox at the paper's Table 4
 * operating points plus what a real bench adds, the unloaded tape calibration and
 * campaign.ini (docs/validate.md). */
#include "cli.h"
#include "model_options.h"

#include "gearbench/model.h"
#include "gearbench/synth.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char description[] =
    "Generate a realistic bench campaign for `gearbench validate` (the paper's bench data\n"
    "are confidential): the LP model of the parameter file with a few documented\n"
    "deviations, the \"true gearbox\" (masses and inertias +5 to +7.5 %, mu 0.056, worm\n"
    "axial bearing 0.85e8 and gear z bearing 1.2e8 N/m), simulated at 1200/1800/2100 rpm\n"
    "x 4/8/12 N m (paper Table 4) and over a run-up (600 -> 3000 rpm in 6 s at 8 N m, for\n"
    "the validation's check 3; no motor ripple: a speed law has none), plus what a real\n"
    "bench adds:\n"
    "  - a motor speed ripple locked to the worm (order 2), 0.01 % of the speed, up to\n"
    "    0.15 % at 2100 rpm and 4 N m where the paper's controller could not hold it;\n"
    "  - zebra tapes (25 and 215 ppr) with a butt joint (one stripe 3 % / 2 % short) and\n"
    "    0.3 % rms printing errors; pulses re-synthesised from the simulated shaft angles,\n"
    "    band-limited like the DAQ (0.9 Nyquist), 0.5 mV noise, 2 mV of 50 Hz hum;\n"
    "  - accelerometers near the bearings: bearing force through the housing (mass line\n"
    "    1/m_eff with m_eff 0.75-1.1 kg, two resonances between 1.45 and 5.1 kHz, AC\n"
    "    coupling at 1 Hz), 50 Hz pick-up and harmonics (2e-3 m/s^2 at 50 Hz), a worm\n"
    "    bearing tone at 3.57 worm orders, a 137 Hz fan, 3e-4 m/s^2 rms sensor noise;\n"
    "  - 24-bit ADCs over +-1024 m/s^2 and +-8 V, float32 HDF5 with deflate 9.\n"
    "The noise is seeded (xoshiro256**, one stream per tape, test and channel): the same\n"
    "seed gives the same channel data bit for bit, whichever tests are selected.\n"
    "\n"
    "DIR receives bench/NAME.h5 (tach_worm, tach_gear, acc_worm_x|y|z, acc_gear_x|y|z at\n"
    "25600 Hz, /meta with the operating point, seed and effects), calibration.h5 (both\n"
    "tapes in an unloaded run at 1200 rpm: their geometry for the TE, docs/tach.md) and\n"
    "campaign.ini (every test, [pairs] acc_* = bearing_*, [tolerances],\n"
    "tape_calibration, params = the parameter file as a path relative to DIR). Each file\n"
    "is written atomically; recordings not selected are left alone.\n";

static const char epilog[] =
    "output: -o DIR is the campaign folder (created if missing); --json prints {\"dir\", \"seed\", \"revolutions\" or \"duration_s\",\n"
    "\"recordings\": [names], \"bytes\", \"seconds\"}. --set changes the true gearbox\n"
    "after the deviations, e.g. --set friction.mu=0.05.\n"
    "\n"
    "Example (regenerates the shipped campaign bit for bit, then validates it):\n"
    "  $ gearbench synth --seed 1 -o datasets/campaign\n"
    "  gearbench synth: 10 tests + calibration (seed 1, 68 worm revolutions each) ->\n"
    "  datasets/campaign: 7.75 MB in 10.0 s\n"
    "  $ gearbench validate datasets/campaign/campaign.ini -o out/demo\n"
    "  $ gearbench synth --tests 1200rpm_4Nm --quiet --json -o /tmp/one\n"
    "  {\"dir\":\"/tmp/one\",\"seed\":1,\"revolutions\":68.0,\"recordings\":[\"1200rpm_4Nm\"],\n"
    "  \"bytes\":812421,\"seconds\":0.65}\n"
    "\n"
    "exit codes: 0 ok, 64 bad option or unknown test, 65 simulation failure, 66\n"
    "parameter file missing, 73 cannot create DIR or a file in it, 74 I/O error, 75\n"
    "another gearbench is writing DIR, 78 bad parameters or --set\n";

typedef struct synth_args {
    cli_model_options mo;   /* --params and --set only */
    long seed;
    double duration;
    const char *tests;
    cli_output out;
    int quiet;
} synth_args;

static const cli_option options[] = {
    CLI_INT("seed", 0, synth_args, seed, 0, INFINITY, 0, "N",
            "tapes and noise (default 1: the shipped set)"),
    CLI_DOUBLE("duration", 0, synth_args, duration, 0.5, 60.0, 0, "S",
               "seconds per test (default: 68 worm revolutions, 3.4 s at 1200 rpm, 1.94 s at "
               "2100 rpm: 2.27 gear revolutions, as the gear tape's calibration match needs 2)"),
    CLI_STRING("tests", 0, synth_args, tests, "a,b",
               "only these recordings: test names (1200rpm_4Nm, ..., 2100rpm_12Nm) and/or "
               "'calibration'"),
    CLI_GROUP(synth_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_DIR),
    CLI_FLAG("quiet", 0, synth_args, quiet, "no summary line on stderr"),
    CLI_GROUP(synth_args, mo, cli_model_table, "", CLI_MODEL_FILE_ONLY),
    CLI_END_OPTIONS
};

extern const gb_command gb_cmd_synth;

static int run(int argc, char **argv)
{
    const char *cmd = "synth";
    synth_args a = { .seed = 1, .duration = NAN };
    cli_model_options_init(&a.mo);
    int rc = cli_parse(&gb_cmd_synth, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        return rc < 0 ? 0 : rc;
    }
    const char *output = a.out.path, *params = a.mo.params, *tests_arg = a.tests;
    int json = a.out.json, quiet = a.quiet;
    long seed = a.seed;
    double duration = a.duration;
    const char **sets = a.mo.sets.v;
    size_t n_sets = a.mo.sets.n;
    char **tests = NULL;
    size_t n_tests = 0;
    if (output == NULL) {
        rc = cli_usage(cmd, "no output: give -o DIR");
        goto done;
    }
    if (tests_arg != NULL && cli_split_list("--tests", tests_arg, &tests, &n_tests) != GB_OK) {
        rc = cli_usage(cmd, "%s", gb_error_message());
        goto done;
    }

    gb_synth_config cfg;
    gb_synth_config_init(&cfg);
    cfg.seed = (uint64_t)seed;
    if (!isnan(duration))
        cfg.duration_s = duration;
    gb_synth_campaign_options opt;
    gb_synth_campaign_options_init(&opt);
    opt.params_path = params;
    opt.sets = sets;
    opt.n_sets = n_sets;
    opt.tests = (const char *const *)tests;
    opt.n_tests = n_tests;
    opt.progress = cli_progress;
    opt.progress_user = (void *)"synth";

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    size_t bytes = 0;
    int code = gb_synth_campaign(&cfg, &opt, output, &bytes);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (code != GB_OK) {
        /* an unknown or repeated test name is a usage error */
        rc = (code == GB_ENOTFOUND || code == GB_EINVAL) ? cli_usage(cmd, "%s", gb_error_message())
                                                         : cli_fail(cmd, code, NULL);
        goto done;
    }
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    size_t n_rec = tests ? n_tests : cfg.n_tests + 1;
    if (!quiet) {
        char what[64];
        if (tests == NULL)
            snprintf(what, sizeof what, "%zu tests + calibration", cfg.n_tests);
        else
            snprintf(what, sizeof what, "%zu recording%s", n_tests, n_tests == 1 ? "" : "s");
        char len[64];
        if (cfg.duration_s > 0.0)
            snprintf(len, sizeof len, "%g s each", cfg.duration_s);
        else
            snprintf(len, sizeof len, "%g worm revolutions each", cfg.revolutions);
        fprintf(stderr, "gearbench %s: %s (seed %ld, %s) -> %s: %.2f MB in %.1f s\n", cmd, what,
                seed, len, output, (double)bytes / 1e6, secs);
    }
    if (json) {
        json_t *doc = json_object(), *list = json_array();
        if (doc == NULL || list == NULL) {
            json_decref(doc);
            json_decref(list);
            rc = cli_fail(cmd, GB_ENOMEM, "out of memory");
            goto done;
        }
        for (size_t i = 0; i < n_rec; i++) {
            const char *name = tests ? tests[i] : (i < cfg.n_tests ? cfg.tests[i].name : GB_SYNTH_CALIBRATION);
            json_array_append_new(list, gb_json_text(name));
        }
        gb_json_set(doc, "dir", gb_json_text(output));
        gb_json_set(doc, "seed", json_integer((json_int_t)seed));
        if (cfg.duration_s > 0.0)
            gb_json_set(doc, "duration_s", json_real(cfg.duration_s));
        else
            gb_json_set(doc, "revolutions", json_real(cfg.revolutions));
        gb_json_set(doc, "recordings", list);
        gb_json_set(doc, "bytes", json_integer((json_int_t)bytes));
        gb_json_set(doc, "seconds", json_real(secs));
        rc = cli_print_json(cmd, doc);
    } else {
        rc = cli_finish_stdout(cmd);
    }
done:
    free(sets);
    cli_free_list(tests);
    return rc;
}

const gb_command gb_cmd_synth = {
    .name = "synth", .summary = "generate the synthetic bench campaign (datasets/campaign)",
    .synopsis = "[--params FILE] [--seed N] [--duration S] [--tests a,b,...]\n"
                "[--set SECTION.KEY=VALUE]... [--json] [--quiet] -o DIR",
    .description = description, .options = options, .epilog = epilog, .run = run};
