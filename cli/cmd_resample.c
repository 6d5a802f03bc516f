/* `gearbench resample`: channels resampled at uniform angles of a reference shaft
 * (docs/angle.md: anti-aliased, band-limited), written as an angle-domain recording. */
#include "angle_cli.h"
#include "cli.h"

#include "gearbench/output.h"
#include "gearbench/chain.h"

#include <math.h>
#include <stdint.h>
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

/* The chain's streamed output into the recording writer, a block at a time
 * (gb_chain_stream_file): the channels and the time channel added once the
 * revolutions are known, the samples appended as they come, the meta at the end. */
typedef struct resample_out {
    gb_recording_writer *w;
    size_t time_channel;     /* writer index of time_at_angle_s, or SIZE_MAX */
} resample_out;

static int out_begin(void *ctx, const gb_chain_result *res)
{
    resample_out *o = ctx;
    const size_t n = res->revolutions * res->samples_per_rev;
    const double rate = (double)res->samples_per_rev;
    int rc = GB_OK, have_time = 0;
    for (size_t i = 0; rc == GB_OK && i < res->n_channels; i++) {
        have_time |= strcmp(res->channels[i].name, "time_at_angle_s") == 0;
        rc = gb_recording_writer_add(o->w, res->channels[i].name, res->channels[i].unit, rate, 0, n);
    }
    o->time_channel = SIZE_MAX;
    if (rc == GB_OK && !have_time) {
        rc = gb_recording_writer_add(o->w, "time_at_angle_s", "s", rate, 0, n);
        o->time_channel = res->n_channels;
    }
    return rc;
}

static int out_samples(void *ctx, const size_t *chan, size_t k, const double *const *y,
                       const double *t, size_t n)
{
    resample_out *o = ctx;
    int rc = GB_OK;
    for (size_t i = 0; rc == GB_OK && i < k; i++)
        rc = gb_recording_writer_append(o->w, chan[i], y[i], n);
    if (rc == GB_OK && t != NULL && o->time_channel != SIZE_MAX)
        rc = gb_recording_writer_append(o->w, o->time_channel, t, n);
    return rc;
}

/* the streamed run: the angle commands' chain options (angle_chain_options), any speed */
static int stream_chain(const angle_args *a, gb_chain_result **res_out)
{
    *res_out = NULL;
    gb_chain_options opt;
    int rc = angle_chain_options("resample", a, 0, &opt);
    if (rc != 0)
        return rc;
    /* the resampled signals are valid over any speed law (the anti-aliasing is in
     * orders, the fine grid sized for the slowest speed: docs/angle.md), so a run-up is
     * resampled, not refused; only a TSA needs a steady speed */
    opt.max_speed_variation = INFINITY;
    gb_read_options ro;
    read_cli_to_options(&a->r, &ro);
    gb_write_options wo = { .format = cli_output_format(a->output), .float32 = a->float32,
                            .deflate_level = -1 };
    resample_out o = { .w = gb_recording_writer_create(a->output, &wo) };
    if (o.w == NULL)
        return cli_fail("resample", gb_error_code(), NULL);
    gb_chain_stream st = { out_begin, out_samples, &o };
    gb_chain_result *res = gb_chain_stream_file(a->rec, &ro, &opt, &st);
    if (res == NULL) {
        gb_recording_writer_abort(o.w);
        if (a->t.ppr == 0 && gb_error_code() == GB_EINVAL && strstr(gb_error_message(), "has no ppr attribute"))
            return cli_usage("resample", "tach channel '%s' has no ppr attribute: give --ppr N", a->tach);
        return cli_fail("resample", gb_error_code(), NULL);
    }
    gb_recording *meta = gb_recording_create();
    int lr = meta == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : angle_set_meta(meta, res, a->tach);
    if (lr != GB_OK) {
        gb_recording_writer_abort(o.w);
        lr = gb_error_code();
    } else {
        lr = gb_recording_writer_finish(o.w, meta);
    }
    gb_recording_destroy(meta);
    if (lr != GB_OK) {
        gb_chain_result_destroy(res);
        return cli_fail("resample", lr, NULL);
    }
    if (a->t.tape_correction)
        fprintf(stderr, "gearbench resample: tach '%s': tape geometry estimated from this recording; it "
                        "removes everything synchronous with this shaft from its own angle\n", a->tach);
    *res_out = res;
    return 0;
}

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
    gb_chain_result *res = NULL;
    rc = stream_chain(&a, &res);
    if (rc == 0) {
        if (a.json) {
            json_t *doc = json_object(), *names = json_array();
            if (doc != NULL && names != NULL) {
                gb_json_set(doc, "output", gb_json_text(a.output));
                gb_json_set(doc, "revolutions", json_integer((json_int_t)res->revolutions));
                gb_json_set(doc, "samples_per_rev", json_integer((json_int_t)res->samples_per_rev));
                gb_json_set(doc, "mean_rpm", json_real(res->mean_rpm));
                for (size_t i = 0; i < res->n_channels; i++)
                    json_array_append_new(names, gb_json_text(res->channels[i].name));
                gb_json_set(doc, "channels", names);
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
