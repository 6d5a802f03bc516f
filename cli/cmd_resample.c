/* `gearbench resample`: channels resampled at uniform angles of a reference shaft
 * (docs/angle.md: anti-aliased, band-limited), written as an angle-domain recording. */
#include "angle_cli.h"
#include "cli.h"

#include "gearbench/output.h"
#include "gearbench/chain.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Resample channels at S uniform angles per revolution of the shaft of tach\n"
    "channel CH, over the whole revolutions the recording (or --from/--to) holds, from\n"
    "the first edge of stripe 0 of the tape: anti-aliased so that nothing above S/2\n"
    "orders aliases, then interpolated band-limited (order amplitudes within 1e-4).\n"
    "\n"
    "The output recording holds, for each processed channel, R * S samples in its own\n"
    "unit whose 'sample_rate' is S samples per REVOLUTION (CSV: the time_s column is in\n"
    "revolutions), plus a channel 'time_at_angle_s' (s) with the time of each angle\n"
    "sample; meta: domain = \"angle\", samples_per_rev, revolutions, mean_rpm,\n"
    "reference_tach, theta_start_rad, first_edge_s, last_edge_s. `gearbench orders OUT`\n"
    "takes it as input.\n";

static const char epilog[] =
    "output: -o FILE is required; --json prints {\"output\", \"revolutions\",\n"
    "\"samples_per_rev\", \"mean_rpm\", \"channels\": [names], \"first_edge_s\",\n"
    "\"last_edge_s\", \"repairs\": [{\"time_s\", \"kind\"}]} instead of the summary.\n"
    "\n"
    "example:\n"
    "  gearbench resample bench/1200rpm_4Nm.h5 --tach tach_worm --ppr 25 -o angle.h5\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, unknown channel or a --ppr that contradicts the\n"
    "channel's attribute, 65 bad data, 66 missing input, 73 cannot create the output,\n";

#define RESAMPLE_OPTIONS (ANGLE_OPT_ALWAYS | ANGLE_OPT_OUTPUT | ANGLE_OPT_FLOAT32 | ANGLE_OPT_JOBS)
static const cli_option options[] = { CLI_INCLUDE(angle_cli_table, RESAMPLE_OPTIONS), CLI_END_OPTIONS };
static const cli_positional positionals[] = {
    CLI_ARG("REC", angle_args, rec, 0, "no recording given", "the time recording"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_resample;

static int run_resample(int argc, char **argv)
{
    angle_args a;
    int rc = angle_parse(&gb_cmd_resample, argc, argv, RESAMPLE_OPTIONS | ANGLE_OPT_TACH_REQUIRED, &a);
    if (rc == 0 && a.output == NULL)
        rc = cli_usage("resample", "no output: give -o OUT.h5 or OUT.csv");
    if (rc == 0)
        rc = angle_check_output("resample", &a);
    if (rc != 0) {
        angle_args_free(&a);
        return rc < 0 ? 0 : rc;
    }
    /* the resampled signals are valid over any speed law (the anti-aliasing is in orders,
     * the fine grid sized for the slowest speed: docs/angle.md), so a run-up is resampled,
     * not refused; only a TSA needs a steady speed */
    a.max_speed_variation = INFINITY;
    gb_chain_result *res = NULL;
    rc = angle_run_chain("resample", &a, 1, &res);
    if (rc == 0) {
        const size_t n = res->revolutions * res->samples_per_rev;
        const double rate = (double)res->samples_per_rev;
        gb_recording *out = gb_recording_create();
        int lr = out == NULL ? GB_ENOMEM : angle_set_meta(out, res, a.tach);
        for (size_t i = 0; lr == GB_OK && i < res->n_channels; i++) {
            lr = gb_recording_add(out, res->channels[i].name, res->channels[i].unit, rate, res->channels[i].angle, n);
        }
        if (lr == GB_OK && gb_recording_find(out, "time_at_angle_s") < 0)
            lr = gb_recording_add(out, "time_at_angle_s", "s", rate, res->t_query, n);
        rc = lr != GB_OK ? cli_fail("resample", lr, NULL) : angle_write("resample", &a, out);
        gb_recording_destroy(out);
    }
    if (rc == 0) {
        if (a.json) {
            json_t *doc = json_object(), *names = json_array();
            if (doc != NULL && names != NULL) {
                json_object_set_new(doc, "output", json_string(a.output));
                json_object_set_new(doc, "revolutions", json_integer((json_int_t)res->revolutions));
                json_object_set_new(doc, "samples_per_rev", json_integer((json_int_t)res->samples_per_rev));
                json_object_set_new(doc, "mean_rpm", json_real(res->mean_rpm));
                for (size_t i = 0; i < res->n_channels; i++)
                    json_array_append_new(names, json_string(res->channels[i].name));
                json_object_set_new(doc, "channels", names);
                if (angle_json_span(doc, res) != GB_OK) {
                    json_decref(doc);
                    doc = NULL;
                }
            } else {
                json_decref(doc);
                json_decref(names);
                doc = NULL;
            }
            rc = cli_print_json("resample", doc);
        } else {
            printf("resampled %zu channel%s over %zu revolutions of %zu samples (mean %.2f rpm) -> '%s'\n",
                   res->n_channels, res->n_channels == 1 ? "" : "s", res->revolutions,
                   res->samples_per_rev, res->mean_rpm, a.output);
            angle_print_span(res, a.tach);
            rc = cli_finish_stdout("resample");
        }
    }
    gb_chain_result_destroy(res);
    angle_args_free(&a);
    return rc;
}

const gb_command gb_cmd_resample = {
    .name = "resample", .summary = "resample channels at uniform shaft angles (angle domain)",
    .synopsis = "REC --tach CH [options] -o OUT.h5|OUT.csv", .description = description,
    .options = options, .positionals = positionals, .epilog = epilog, .run = run_resample };
