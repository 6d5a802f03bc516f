/* `gearbench validate CAMPAIGN -o DIR` (docs/validate.md): parse the options, run
 * the campaign through the library (gb_validate_to_dir), print a summary table (or the
 * JSON summary). The science is in src/validate. */
#include "cli.h"
#include "model_options.h"

#include "gearbench/validate.h"
#include "gearbench/results.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char description[] =
    "Validate the worm gear LP model against a bench campaign (docs/validate.md, the paper's\n"
    "checks 1 and 2). For every [test NAME] of the campaign file: process the bench\n"
    "recording (IAS, angle domain, TSA, orders, Index_TSA, TE from the two encoders),\n"
    "simulate the same operating point with the campaign's parameters, process the\n"
    "simulation through the same chain, compare the TSA shapes (check 1: correlation,\n"
    "normalised RMS difference, shift) and the Index_TSA series over speed and torque of\n"
    "the channel pairs (check 2: trend agreement, largest normalised difference); then\n"
    "test the paper's findings on experiment and model. Tests run in parallel.\n"
    "A run-up test (kind = runup, or a speed_profile) gets check 3 instead: the order cuts\n"
    "of the mesh order's multiples (runup_orders, 1x,2x) over speed, bench against the\n"
    "model run over the same speed law (the campaign's, or the ramp fitted to the worm\n"
    "tach): correlation, the resonance peaks' speeds and heights.\n"
    "\n"
    "DIR receives results.json, tests.csv, check2.csv, trends.csv, te_tsa.csv and\n"
    "report.html, written in DIR.tmp.XXXXXX beside DIR and moved into place at the end:\n"
    "a failed run leaves nothing half-written (other files in DIR are left alone).\n"
    "\n"
    "campaign file (paths relative to it):\n"
    "  [campaign]  name, params = worm-gear.ini, tach_worm = tach_worm, tach_gear = tach_gear,\n"
    "              optional: worm_ppr, gear_ppr, samples_per_rev (1024), tape_calibration = REC,\n"
    "              gear_tape_correction = no, sim_duration_s, pulses = repair|refuse (or\n"
    "              repair_pulses = yes|no), description; the tach options of both bench\n"
    "              tachs (docs/tach.md): threshold, hysteresis (0.1), edges = rising|falling,\n"
    "              tolerance (0.35), ppr_override = no (a worm_ppr/gear_ppr that contradicts\n"
    "              the channel's ppr attribute is refused); check 3: runup_orders = 1x,2x,\n"
    "              line_frequency_hz = 50 (speeds where mains pick-up meets a cut left out)\n"
    "  [tolerances] te_correlation_min (0.8), te_nrmse_max (0.2), te_magnitude_ratio_max (2),\n"
    "              channel_correlation_min (none), channel_nrmse_max (none),\n"
    "              trend_agreement_min (0.5), normalized_difference_max (0.4),\n"
    "              runup_correlation_min (0.9), runup_peak_speed_max (0.05),\n"
    "              runup_peak_ratio_max (2); 'none' disables one\n"
    "  [pairs]     bench_channel = model_channel, e.g. acc_worm_y = bearing_worm_y\n"
    "  [test NAME] recording = bench/NAME.h5, worm_speed_rpm = 1200, gear_torque_Nm = 4,\n"
    "              optional from_s, to_s: only the revolutions within that part (s);\n"
    "              a run-up: kind = runup and/or speed_profile = tach|ramp:R0:R1:S|FILE,\n"
    "              gear_torque_Nm, no worm_speed_rpm\n"
    "  An unknown key is refused with the nearest known one (did you mean).\n"
    "\n"
    "Each test's declared worm_speed_rpm must be within 2 % of the mean speed its worm\n"
    "tach measures, else the test fails (both numbers in the report, results.json\n"
    "tests[].speed_check and the summary; exit 1).\n";

static const char epilog[] =
    "output: -o DIR (created with its parents) receives the files above; --json prints a\n"
    "summary of results.json (no arrays) on stdout.\n"
    "\n"
    "example:\n"
    "  gearbench validate datasets/campaign/campaign.ini -o out/demo\n"
    "\n"
    "exit codes: 0 every check passed, 1 a check failed its tolerance (the outputs are\n"
    "complete), 64 bad option or unknown test, 65 a recording cannot be processed, 66 a\n"
    "file cannot be opened, 73 the output folder cannot be created, 74 I/O error,\n"
    "75 another gearbench is writing DIR, 78 bad campaign or parameters\n";

typedef struct validate_args {
    cli_model_options mo;   /* --set only: applied to the campaign's parameters */
    const char *campaign, *tests;
    long jobs;
    int no_report, quiet;
    cli_output out;
} validate_args;

static const cli_option options[] = {
    CLI_INT("jobs", 'j', validate_args, jobs, 1, 1024, 0, "N", "worker threads (default: all cores)"),
    CLI_STRING("tests", 0, validate_args, tests, "a,b", "validate only these tests"),
    CLI_FLAG("no-report", 0, validate_args, no_report, "skip report.html"),
    CLI_GROUP(validate_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_DIR),
    CLI_FLAG("quiet", 0, validate_args, quiet, "no progress bar and no summary table"),
    CLI_GROUP(validate_args, mo, cli_model_table, "", 0x2u),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("CAMPAIGN", validate_args, campaign, 0, "no campaign file given",
            "the campaign file (INI, docs/validate.md)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_validate;

static void print_summary(const gb_validation *v, const char *dir, double seconds)
{
    const gb_campaign *c = v->campaign;
    char runups[48] = "";
    if (v->n_runups > 0)
        snprintf(runups, sizeof runups, ", %zu run-up%s", v->n_runups, v->n_runups == 1 ? "" : "s");
    printf("campaign '%s' (%s): %zu tests%s, %zu pairs -> %s\n\n", c->name, c->path, v->n_tests,
           runups, c->n_pairs, dir);
    if (v->n_tests > 0)
        printf("%-20s %8s %7s %9s %9s %9s %10s  %s\n", "test", "rpm", "N m", "TE corr", "TE nrmse",
               "TE ratio", "shift deg", "check 1");
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_test_result *t = &v->tests[i];
        printf("%-20s %8.6g %7.4g %9.4f %9.4f %9.3g %10.2f  %s\n", t->test->name, t->test->worm_speed_rpm,
               t->test->gear_torque_Nm, t->te.correlation, t->te.nrmse, t->te_magnitude_ratio,
               t->te.shift_deg, t->pass ? "pass" : "FAIL");
        if (!t->speed_pass)
            printf("    FAIL speed: %s\n", t->speed_note);
        if (t->torque_pass == 0)
            printf("    FAIL torque: %s\n", t->torque_note);
    }
    if (v->n_series > 0) {
        printf("\n%-24s %7s %13s %9s  %s\n", "check 2 series", "pairs", "min agreement", "max diff",
               "check 2");
        for (size_t s = 0; s < v->n_series; s++) {
            const gb_series_result *sr = &v->series[s];
            char lab[64];
            snprintf(lab, sizeof lab, "%s at %g %s", sr->kind == GB_SERIES_SPEED ? "speed" : "torque",
                     sr->fixed, sr->kind == GB_SERIES_SPEED ? "N m" : "rpm");
            size_t ok = 0, judged = 0;
            double amin = INFINITY, dmax = 0.0;
            for (size_t k = 0; k < c->n_pairs; k++) {
                const gb_series_pair *sp = &sr->pairs[k];
                judged += sp->pass >= 0;
                ok += sp->pass == 1;
                amin = fmin(amin, sp->trend.agreement);
                dmax = fmax(dmax, sp->trend.max_difference);
            }
            char frac[32];
            snprintf(frac, sizeof frac, "%zu/%zu", ok, judged);
            printf("%-24s %7s %13.3f %9.3f  %s\n", lab, frac, amin, dmax,
                   judged == 0 ? "-" : ok == judged ? "pass" : "FAIL");
            for (size_t k = 0; k < c->n_pairs; k++) {
                const gb_series_pair *sp = &sr->pairs[k];
                if (sp->pass == 0)
                    printf("    FAIL %s vs %s: agreement %.3f, max normalised difference %.3f\n",
                           c->pairs[k].bench, c->pairs[k].model, sp->trend.agreement,
                           sp->trend.max_difference);
            }
        }
    }
    if (v->n_runups > 0) {
        printf("\n%-24s %13s %6s %9s %7s  %s\n", "check 3 run-up", "rpm", "cuts", "min corr",
               "peaks", "check 3");
        for (size_t i = 0; i < v->n_runups; i++) {
            const gb_runup_result *r = &v->runups[i];
            double cmin = INFINITY;
            size_t ok = 0, peaks = 0;
            for (size_t k = 0; k < r->n_cuts; k++) {
                const gb_runup_cut *cu = &r->cuts[k];
                if (cu->correlation_pass >= 0)   /* a flat cut's is not judged */
                    cmin = fmin(cmin, cu->correlation);
                ok += cu->correlation_pass != 0 && cu->peak_speed_pass != 0 && cu->peak_ratio_pass != 0;
                peaks += cu->num_peak;
            }
            char span[40], frac[24];
            snprintf(span, sizeof span, "%.0f-%.0f", r->rpm[0], r->rpm[r->n_grid - 1]);
            snprintf(frac, sizeof frac, "%zu/%zu", ok, r->n_cuts);
            printf("%-24s %13s %6s %9.3f %7zu  %s\n", r->test->name, span, frac, cmin, peaks,
                   r->pass ? "pass" : "FAIL");
            printf("    model speed law %s (%s)\n", r->speed_law,
                   r->law_from_tach ? "fitted to the worm tach" : "the campaign's");
            for (size_t k = 0; k < r->n_cuts; k++) {
                const gb_runup_cut *cu = &r->cuts[k];
                int bad = cu->correlation_pass == 0 || cu->peak_speed_pass == 0 || cu->peak_ratio_pass == 0;
                if (!bad && !cu->num_peak)
                    continue;
                printf("    %s %s %gx: correlation %.3f; %s", bad ? "FAIL" : "    ",
                       cu->pair < c->n_pairs ? c->pairs[cu->pair].bench : "te", cu->multiple,
                       cu->correlation, cu->peak_note);
                if (cu->exp_peak && cu->num_peak)
                    printf(" (speed %+.1f %%, height ratio %.2f)",
                           100.0 * (cu->exp_peak_rpm / cu->num_peak_rpm - 1.0), cu->peak_ratio);
                printf("\n");
            }
        }
    }
    printf("\nfindings (experiment / model):\n");
    for (size_t i = 0; i < GB_FINDINGS; i++) {
        const gb_finding *f = &v->findings[i];
        const char *e = f->exp == GB_FINDING_HOLDS ? "holds" : f->exp == GB_FINDING_FAILS ? "does not hold" : "cannot tell";
        const char *m = f->num == GB_FINDING_HOLDS ? "holds" : f->num == GB_FINDING_FAILS ? "does not hold" : "cannot tell";
        printf("  %-24s %s / %s\n", f->id, e, m);
    }
    if (v->pass)
        printf("\nresult: PASS (%zu checks)\n", v->checks);
    else
        printf("\nresult: FAIL (%zu of %zu checks outside their tolerances)\n", v->failed, v->checks);
    double ru = 0.0;
    for (size_t i = 0; i < v->n_runups; i++)
        ru += v->runups[i].seconds;
    if (v->n_runups > 0)
        printf("time: %.2f s (set-up %.2f, tests %.2f on %d threads, run-ups %.2f, checks %.3f)\n",
               seconds, v->seconds_setup, v->seconds_tests, v->jobs, ru, v->seconds_checks);
    else
        printf("time: %.2f s (set-up %.2f, tests %.2f on %d threads, checks %.3f)\n", seconds,
               v->seconds_setup, v->seconds_tests, v->jobs, v->seconds_checks);
}

/* the footer date: SOURCE_DATE_EPOCH (reproducible builds) or today, UTC */
static void footer_date(char *buf, size_t n)
{
    const char *sde = getenv("SOURCE_DATE_EPOCH");
    time_t t = sde != NULL ? (time_t)strtoll(sde, NULL, 10) : time(NULL);
    struct tm tm;
    if (gmtime_r(&t, &tm) == NULL || strftime(buf, n, "%Y-%m-%d", &tm) == 0)
        buf[0] = '\0';
}

static int run(int argc, char **argv)
{
    const char *cmd = "validate";
    validate_args a = { .jobs = 0 };
    cli_model_options_init(&a.mo);
    int rc = cli_parse(&gb_cmd_validate, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        return rc < 0 ? 0 : rc;
    }
    const char *out = a.out.path, *tests = a.tests;
    const char **sets = a.mo.sets.v;
    size_t n_sets = a.mo.sets.n;
    long jobs = a.jobs;
    int json = a.out.json, quiet = a.quiet, report = !a.no_report;
    if (out == NULL) {
        rc = cli_usage(cmd, "no output folder given (-o DIR)");
        goto done;
    }
    const char *path = a.campaign;
    gb_campaign *c = gb_campaign_load(path);
    if (c == NULL) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    for (size_t i = 0; i < n_sets; i++) {
        if (gb_campaign_set(c, sets[i]) != GB_OK) {
            rc = cli_fail(cmd, gb_error_code(), "%s%s", gb_error_message(), cli_param_hint(sets[i]));
            gb_campaign_destroy(c);
            goto done;
        }
    }
    if (tests != NULL) {
        char **names = NULL;
        size_t n = 0;
        int lr = cli_split_list("--tests", tests, &names, &n);
        if (lr != GB_OK) {   /* out of memory is no usage error */
            rc = lr == GB_ENOMEM ? cli_fail(cmd, lr, NULL) : cli_usage(cmd, "%s", gb_error_message());
            gb_campaign_destroy(c);
            goto done;
        }
        int sr = gb_campaign_select(c, (const char *const *)names, n);
        cli_free_list(names);
        if (sr != GB_OK) {
            rc = sr == GB_ENOMEM ? cli_fail(cmd, sr, NULL) : cli_usage(cmd, "%s", gb_error_message());
            gb_campaign_destroy(c);
            goto done;
        }
    }
    char date[32];
    footer_date(date, sizeof date);
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    opt.jobs = (int)jobs;
    opt.write_report = report;
    opt.date = date[0] ? date : NULL;
    if (!quiet) {
        opt.progress = cli_progress;
        opt.progress_user = (void *)"validate";
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    gb_validation *v = NULL;
    int status = gb_validate_to_dir(c, out, &opt, &v);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double seconds = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (v == NULL) {
        rc = cli_fail(cmd, status, NULL);
        gb_campaign_destroy(c);
        goto done;
    }
    char msg[1100];
    snprintf(msg, sizeof msg, "%s", gb_error_message());
    if (json) {
        json_t *doc = gb_validation_json(v, 0, NULL);
        if (doc != NULL)
            gb_json_set(doc, "output", gb_json_text(out));
        rc = cli_print_json(cmd, doc);
    } else if (!quiet) {
        print_summary(v, out, seconds);
        rc = cli_finish_stdout(cmd);
    }
    if (rc == 0 && status != GB_OK)
        rc = cli_fail(cmd, status, "%s", msg);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
done:
    free(sets);
    return rc;
}

const gb_command gb_cmd_validate = {
    .name = "validate", .summary = "validate the model against a bench campaign (checks 1, 2 and 3, report)",
    .synopsis = "CAMPAIGN -o DIR [options]", .description = description, .options = options,
    .positionals = positionals, .epilog = epilog, .run = run};
