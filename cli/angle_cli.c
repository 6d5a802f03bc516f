/* The options and plumbing the angle-domain subcommands (tsa, resample, orders) share:
 * see angle_cli.h. */
#include "angle_cli.h"
#include "gearbench/chain.h"
#include "cli.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void angle_args_free(angle_args *a)
{
    if (a == NULL)
        return;
    cli_list_free(&a->chan);
    a->channels = NULL;
    read_cli_free(&a->r);
}

static int spr_given(void *base, const cli_option *o, const char *name, const char *arg)
{
    ((angle_args *)base)->have_spr = 1;
    return GB_OK;
}

/* the order is that of the ANGLE_OPT_x bits */
const cli_option angle_cli_table[] = {
    CLI_SECTION("the angle domain (docs/angle.md)"),
    CLI_INT("samples-per-rev", 0, angle_args, samples_per_rev, 4, 1 << 24, CLI_EVEN, "S",
            "angle samples per revolution of the reference shaft, even (default 1024)",
            .fn = spr_given),
    CLI_INT("mesh-order", 0, angle_args, mesh_order, 1, 1 << 23, 0, "K",
            "the mesh order whose amplitude is the index, below S/2 (default 1: the number of "
            "teeth or starts of the reference shaft)"),
    CLI_INT("max-order", 0, angle_args, max_order, 0, 1 << 23, 0, "K",
            "the highest order listed (default S/2 - 1)"),
    CLI_LIST("channels", angle_args, chan, "a,b",
             "the channels to process (default: every channel but the tach channels)"),
    CLI_DOUBLE("max-speed-variation", 0, angle_args, max_speed_variation, 0.0, 1000.0, CLI_LO_OPEN,
               "PCT", "refuse a record whose speed varies more than PCT % over the analysed "
               "revolutions (default: the library's, docs/angle.md)"),
    CLI_GROUP(angle_args, out, cli_output_table, "", CLI_OUTPUT_JSON),
    CLI_FLAG("float32", 0, angle_args, float32, "HDF5 float32 storage (with -o FILE.h5)"),
    CLI_GROUP(angle_args, out, cli_output_table, "", CLI_OUTPUT_FILE),
    CLI_GROUP(angle_args, t, tach_cli_table, "", 0),
    CLI_GROUP(angle_args, r, read_cli_table, "", 0),
    CLI_INT("jobs", 'j', angle_args, jobs, 1, 1024, 0, "N",
            "threads for the channels (default: one per core; the results do not depend on it)"),
    CLI_END_OPTIONS
};

int angle_parse(const gb_command *command, int argc, char **argv, unsigned allowed, angle_args *a)
{
    const char *cmd = command->name;
    memset(a, 0, sizeof *a);
    tach_cli_init(&a->t, "");
    read_cli_init(&a->r);
    a->samples_per_rev = 1024;
    a->mesh_order = 1;
    a->max_order = -1;
    a->max_speed_variation = NAN;
    int rc = cli_parse(command, argc, argv, a);
    if (rc != 0)
        return rc;
    a->output = a->out.path;
    a->json = a->out.json;
    a->channels = a->chan.items;
    a->n_channels = a->chan.n;
    if (!isnan(a->max_speed_variation))
        a->max_speed_variation /= 100.0;
    a->tach = a->t.channel;
    if ((allowed & ANGLE_OPT_TACH_REQUIRED) && a->tach == NULL)
        return cli_usage(cmd, "no reference tach: give --tach CH (or --edges CH, --angle CH)");
    if (a->tach == NULL && (a->t.set != 0 || a->have_spr || (a->r.set & ((1u << RO_FROM) | (1u << RO_TO))) ||
                            !isnan(a->max_speed_variation)))
        return cli_usage(cmd, "--ppr, --samples-per-rev, --from/--to, --max-speed-variation and the "
                              "pulse options need --tach CH (or --edges CH, --angle CH)");
    if ((rc = tach_cli_check(cmd, &a->t)) != 0 || (rc = read_cli_check(cmd, &a->r)) != 0)
        return rc;
    if ((size_t)a->mesh_order >= (size_t)a->samples_per_rev / 2)
        return cli_usage(cmd, "--mesh-order %ld is not below S/2 = %ld", a->mesh_order,
                         a->samples_per_rev / 2);
    if (a->float32 && (a->output == NULL || cli_output_format(a->output) == GB_FORMAT_CSV))
        return cli_usage(cmd, "--float32 applies to HDF5 output (-o FILE.h5)");
    return 0;
}

int angle_check_output(const char *cmd, const angle_args *a)
{
    if (a->output == NULL)
        return 0;
    char *in = realpath(a->rec, NULL), *out = realpath(a->output, NULL);
    int same = in != NULL && out != NULL && strcmp(in, out) == 0;
    free(in);
    free(out);
    if (same)
        return cli_usage(cmd, "-o '%s' is the input recording; refusing to overwrite it", a->output);
    return 0;
}

/* An explicit --ppr must agree with the tach channel's attribute (unless
 * --ppr-override): the attribute is read from the file (the tach channel alone). */
int angle_check_ppr(const char *cmd, const angle_args *a)
{
    if (a->t.ppr <= 0 || a->t.ppr_override || a->t.source == GB_TACH_ANGLE)
        return 0;
    gb_read_options ro;
    read_cli_to_options(&a->r, &ro);
    const char *load[1] = { a->tach };
    ro.channels = load;
    ro.n_channels = 1;
    /* the attribute only: the file opened, its samples not read */
    gb_recording_file *f = gb_recording_file_open(a->rec, &ro);
    if (f == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    gb_channel ch;
    int rc = 0, ppr = 0;
    if (gb_recording_file_channel(f, 0, &ch) != GB_OK)
        rc = cli_fail(cmd, gb_error_code(), NULL);
    else
        rc = tach_cli_resolve_ppr(cmd, &a->t, ch.ppr, 0, &ppr);
    gb_recording_file_close(f);
    return rc;
}

int angle_chain_options(const char *cmd, const angle_args *a, int keep_angle_signals,
                        gb_chain_options *opt)
{
    int rc = angle_check_ppr(cmd, a);
    if (rc != 0)
        return rc;
    gb_chain_options_init(opt);
    tach_cli_to_chain(&a->t, opt);
    opt->samples_per_rev = (size_t)a->samples_per_rev;
    opt->mesh_order = (size_t)a->mesh_order;
    opt->channels = (const char *const *)a->channels;
    opt->n_channels = a->n_channels;
    opt->keep_angle_signals = keep_angle_signals;
    opt->jobs = (int)a->jobs;
    opt->drop_time_grid = 1;   /* the commands need the grid's times only with the signals */
    opt->from_s = a->r.from_s;
    opt->to_s = a->r.to_s;
    if (!isnan(a->max_speed_variation))
        opt->max_speed_variation = a->max_speed_variation;
    return 0;
}

int angle_run_chain(const char *cmd, const angle_args *a, int keep_angle_signals,
                    gb_chain_result **res_out)
{
    *res_out = NULL;
    gb_chain_options opt;
    int rc = angle_chain_options(cmd, a, keep_angle_signals, &opt);
    if (rc != 0)
        return rc;
    /* straight from the file: only the tach and the channels processed are read, an
     * HDF5 recording's channels a chunk at a time */
    gb_read_options ro;
    read_cli_to_options(&a->r, &ro);
    gb_chain_result *res = gb_chain_run_file(a->rec, &ro, &opt);
    if (res == NULL) {
        /* the library's "give the pulses per revolution" is --ppr here */
        if (a->t.ppr == 0 && gb_error_code() == GB_EINVAL && strstr(gb_error_message(), "has no ppr attribute"))
            return cli_usage(cmd, "tach channel '%s' has no ppr attribute: give --ppr N", a->tach);
        return cli_fail(cmd, gb_error_code(), NULL);
    }
    if (a->t.tape_correction)
        fprintf(stderr, "gearbench %s: tach '%s': tape geometry estimated from this recording; it "
                        "removes everything synchronous with this shaft from its own angle\n",
                cmd, a->tach);
    *res_out = res;
    return 0;
}

void angle_edge_span(const gb_chain_result *res, double *first_s, double *last_s)
{
    *first_s = res->first_edge_s;
    *last_s = res->last_edge_s;
    if (res->last_edge_s > res->first_edge_s || res->revolutions == 0 || res->t_query == NULL)
        return;
    /* the grid starts on an edge (of stripe 0) and spans whole revolutions */
    const double *t = gb_tach_edge_times(res->tach);
    size_t n = gb_tach_edge_count(res->tach), k0 = 0;
    const size_t P = (size_t)gb_tach_ppr(res->tach);
    for (size_t k = 1; k < n; k++)
        if (fabs(t[k] - res->t_query[0]) < fabs(t[k0] - res->t_query[0]))
            k0 = k;
    *first_s = n > 0 ? t[k0] : NAN;
    *last_s = k0 + res->revolutions * P < n ? t[k0 + res->revolutions * P] : NAN;
}

int angle_json_span(json_t *doc, const gb_chain_result *res)
{
    double f, l;
    angle_edge_span(res, &f, &l);
    return tach_cli_json_span(doc, res->revolutions, f, l, gb_tach_report(res->tach), 0.0);
}

void angle_print_span(const gb_chain_result *res, const char *tach)
{
    double f, l;
    angle_edge_span(res, &f, &l);
    char label[256];
    snprintf(label, sizeof label, "tach '%s'", tach);
    tach_cli_print_span(label, res->revolutions, f, l, gb_tach_report(res->tach), 0.0);
}

int angle_set_meta(gb_recording *out, const gb_chain_result *res, const char *tach)
{
    int rc = GB_OK;
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "domain", "angle");
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "samples_per_rev", (double)res->samples_per_rev);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "revolutions", (double)res->revolutions);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "mean_rpm", res->mean_rpm);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "reference_tach", tach);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "theta_start_rad", res->theta_start);
    double f, l;
    angle_edge_span(res, &f, &l);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "first_edge_s", f);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "last_edge_s", l);
    return rc;
}

int angle_write(const char *cmd, const angle_args *a, const gb_recording *out)
{
    gb_write_options wo = { .format = cli_output_format(a->output), .float32 = a->float32,
                            .deflate_level = -1 };
    if (gb_recording_write(out, a->output, &wo) != GB_OK)
        return cli_fail(cmd, gb_error_code(), NULL);
    return 0;
}
