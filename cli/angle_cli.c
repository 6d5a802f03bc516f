/* The options and plumbing the angle-domain subcommands (tsa, resample, orders) share:
 * see angle_cli.h. */
#include "angle_cli.h"
#include "gearbench/chain.h"
#include "cli.h"

#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
    OPT_SPR = 256, OPT_MESH, OPT_MAX_ORDER, OPT_CHANNELS, OPT_JSON, OPT_FLOAT32, OPT_MAX_SPEED,
    OPT_TACH_BASE = 0x300, OPT_READ_BASE = 0x400
};

void angle_args_free(angle_args *a)
{
    if (a == NULL)
        return;
    cli_free_list(a->channels);
    a->channels = NULL;
    read_cli_free(&a->r);
}

int angle_parse(const char *cmd, int argc, char **argv, unsigned allowed, angle_args *a)
{
    memset(a, 0, sizeof *a);
    tach_cli_init(&a->t, "");
    read_cli_init(&a->r);
    a->samples_per_rev = 1024;
    a->mesh_order = 1;
    a->max_order = -1;
    a->max_speed_variation = NAN;
    /* this command's own options, then the shared groups: a command is refused an
     * option it does not take as unknown, with the nearest it does take */
    struct option longopts[32];
    size_t n = 0;
    longopts[n++] = (struct option){ "samples-per-rev", required_argument, NULL, OPT_SPR };
    if (allowed & ANGLE_OPT_MESH)
        longopts[n++] = (struct option){ "mesh-order", required_argument, NULL, OPT_MESH };
    if (allowed & ANGLE_OPT_MAX_ORDER)
        longopts[n++] = (struct option){ "max-order", required_argument, NULL, OPT_MAX_ORDER };
    longopts[n++] = (struct option){ "channels", required_argument, NULL, OPT_CHANNELS };
    longopts[n++] = (struct option){ "json", no_argument, NULL, OPT_JSON };
    if (allowed & ANGLE_OPT_FLOAT32)
        longopts[n++] = (struct option){ "float32", no_argument, NULL, OPT_FLOAT32 };
    if (allowed & ANGLE_OPT_MAX_SPEED)
        longopts[n++] = (struct option){ "max-speed-variation", required_argument, NULL, OPT_MAX_SPEED };
    if (allowed & ANGLE_OPT_OUTPUT)
        longopts[n++] = (struct option){ "output", required_argument, NULL, 'o' };
    tach_cli_options(&a->t, TACH_CLI_ALL, OPT_TACH_BASE, longopts, &n);
    read_cli_options(READ_CLI_ALL, OPT_READ_BASE, longopts, &n);
    const char *shortopts = (allowed & ANGLE_OPT_OUTPUT) ? ":o:" : ":";
    int rc = cli_check_options(cmd, argc, argv, shortopts, longopts);
    if (rc != 0)
        return rc;
    const char *chan_arg = NULL;
    optind = 0;
    opterr = 0;
    int c;
    long v;
    while ((c = getopt_long(argc, argv, shortopts, longopts, NULL)) != -1) {
        int handled = 0;
        if (tach_cli_parse(&a->t, OPT_TACH_BASE, c, optarg, &handled) != GB_OK ||
            (!handled && read_cli_parse(&a->r, OPT_READ_BASE, c, optarg, &handled) != GB_OK))
            return cli_usage(cmd, "%s", gb_error_message());
        if (handled)
            continue;
        switch (c) {
        case OPT_SPR:
            if (cli_parse_int("--samples-per-rev", optarg, 4, 1 << 24, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            if (v % 2 != 0)
                return cli_usage(cmd, "--samples-per-rev: %ld is odd (it must be even)", v);
            a->samples_per_rev = v;
            a->have_spr = 1;
            break;
        case OPT_MESH:
            if (cli_parse_int("--mesh-order", optarg, 1, 1 << 23, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            a->mesh_order = v;
            break;
        case OPT_MAX_ORDER:
            if (cli_parse_int("--max-order", optarg, 0, 1 << 23, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            a->max_order = v;
            break;
        case OPT_MAX_SPEED: {
            double pct;
            if (cli_parse_double("--max-speed-variation", optarg, 0.0, 1000.0, &pct) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            if (!(pct > 0.0))
                return cli_usage(cmd, "--max-speed-variation: '%s' is not a percentage in (0, 1000]",
                                 optarg);
            a->max_speed_variation = pct / 100.0;
            break;
        }
        case OPT_CHANNELS: chan_arg = optarg; break;
        case OPT_JSON: a->json = 1; break;
        case OPT_FLOAT32: a->float32 = 1; break;
        case 'o': a->output = optarg; break;
        case ':':
            return cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind >= argc)
        return cli_usage(cmd, "no recording given");
    if (optind + 1 < argc)
        return cli_usage(cmd, "one recording at a time ('%s' is extra)", argv[optind + 1]);
    a->rec = argv[optind];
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
    if (chan_arg != NULL && cli_split_list("--channels", chan_arg, &a->channels, &a->n_channels) != GB_OK)
        return cli_usage(cmd, "%s", gb_error_message());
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
static int check_ppr(const char *cmd, const angle_args *a)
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

int angle_run_chain(const char *cmd, const angle_args *a, int keep_angle_signals,
                    gb_chain_result **res_out)
{
    *res_out = NULL;
    int rc = check_ppr(cmd, a);
    if (rc != 0)
        return rc;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    tach_cli_to_chain(&a->t, &opt);
    opt.samples_per_rev = (size_t)a->samples_per_rev;
    opt.mesh_order = (size_t)a->mesh_order;
    opt.channels = (const char *const *)a->channels;
    opt.n_channels = a->n_channels;
    opt.keep_angle_signals = keep_angle_signals;
    opt.drop_time_grid = 1;   /* the commands need the grid's times only with the signals */
    opt.from_s = a->r.from_s;
    opt.to_s = a->r.to_s;
    if (!isnan(a->max_speed_variation))
        opt.max_speed_variation = a->max_speed_variation;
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
