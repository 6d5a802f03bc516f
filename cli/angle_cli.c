/* The options and plumbing the angle-domain subcommands (tsa, resample, orders) share:
 * see angle_cli.h. */
#include "angle_cli.h"
#include "cli.h"

#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
    OPT_TACH = 256, OPT_PPR, OPT_SPR, OPT_MESH, OPT_MAX_ORDER, OPT_CHANNELS, OPT_NAMES,
    OPT_TAPE, OPT_REPAIR, OPT_FALLING, OPT_THRESHOLD, OPT_JSON, OPT_FLOAT32
};

void angle_args_free(angle_args *a)
{
    if (a == NULL)
        return;
    cli_free_list(a->channels);
    a->channels = NULL;
}

int angle_parse(const char *cmd, int argc, char **argv, unsigned allowed, angle_args *a)
{
    static const struct option longopts[] = {
        { "tach", required_argument, NULL, OPT_TACH },
        { "ppr", required_argument, NULL, OPT_PPR },
        { "samples-per-rev", required_argument, NULL, OPT_SPR },
        { "mesh-order", required_argument, NULL, OPT_MESH },
        { "max-order", required_argument, NULL, OPT_MAX_ORDER },
        { "channels", required_argument, NULL, OPT_CHANNELS },
        { "names", required_argument, NULL, OPT_NAMES },
        { "tape-correction", no_argument, NULL, OPT_TAPE },
        { "repair-pulses", no_argument, NULL, OPT_REPAIR },
        { "falling", no_argument, NULL, OPT_FALLING },
        { "threshold", required_argument, NULL, OPT_THRESHOLD },
        { "json", no_argument, NULL, OPT_JSON },
        { "float32", no_argument, NULL, OPT_FLOAT32 },
        { "output", required_argument, NULL, 'o' },
        { NULL, 0, NULL, 0 }
    };
    memset(a, 0, sizeof *a);
    a->samples_per_rev = 1024;
    a->mesh_order = 1;
    a->max_order = -1;
    a->threshold = NAN;
    const char *chan_arg = NULL;
    optind = 0;
    opterr = 0;
    int c;
    long v;
    while ((c = getopt_long(argc, argv, ":o:", longopts, NULL)) != -1) {
        const char *bad = NULL; /* an option this command does not take */
        switch (c) {
        case OPT_TACH: a->tach = optarg; break;
        case OPT_PPR:
            if (cli_parse_int("--ppr", optarg, 1, 1000000, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            a->ppr = v;
            break;
        case OPT_SPR:
            if (cli_parse_int("--samples-per-rev", optarg, 4, 1 << 24, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            if (v % 2 != 0)
                return cli_usage(cmd, "--samples-per-rev: %ld is odd (it must be even)", v);
            a->samples_per_rev = v;
            a->have_spr = 1;
            break;
        case OPT_MESH:
            if (!(allowed & ANGLE_OPT_MESH)) { bad = "--mesh-order"; break; }
            if (cli_parse_int("--mesh-order", optarg, 1, 1 << 23, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            a->mesh_order = v;
            break;
        case OPT_MAX_ORDER:
            if (!(allowed & ANGLE_OPT_MAX_ORDER)) { bad = "--max-order"; break; }
            if (cli_parse_int("--max-order", optarg, 0, 1 << 23, &v) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            a->max_order = v;
            break;
        case OPT_CHANNELS: chan_arg = optarg; break;
        case OPT_NAMES: a->names = optarg; break;
        case OPT_TAPE: a->tape_correction = 1; break;
        case OPT_REPAIR: a->repair = 1; break;
        case OPT_FALLING: a->falling = 1; break;
        case OPT_THRESHOLD:
            if (cli_parse_double("--threshold", optarg, -1e12, 1e12, &a->threshold) != GB_OK)
                return cli_usage(cmd, "%s", gb_error_message());
            break;
        case OPT_JSON: a->json = 1; break;
        case OPT_FLOAT32:
            if (!(allowed & ANGLE_OPT_FLOAT32)) { bad = "--float32"; break; }
            a->float32 = 1;
            break;
        case 'o':
            if (!(allowed & ANGLE_OPT_OUTPUT)) { bad = "-o"; break; }
            a->output = optarg;
            break;
        case ':':
            return cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
        if (bad != NULL)
            return cli_usage(cmd, "option '%s' does not apply here", bad);
    }
    if (optind >= argc)
        return cli_usage(cmd, "no recording given");
    if (optind + 1 < argc)
        return cli_usage(cmd, "one recording at a time ('%s' is extra)", argv[optind + 1]);
    a->rec = argv[optind];
    if ((allowed & ANGLE_OPT_TACH_REQUIRED) && a->tach == NULL)
        return cli_usage(cmd, "no reference tach: give --tach CHANNEL");
    if (a->tach == NULL && (a->ppr || a->tape_correction || a->repair || a->falling ||
                            !isnan(a->threshold) || a->have_spr))
        return cli_usage(cmd, "--ppr, --samples-per-rev and the pulse options need --tach");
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

int angle_run_chain(const char *cmd, const angle_args *a, int keep_angle_signals,
                    gb_chain_result **res_out)
{
    *res_out = NULL;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = a->tach;
    gb_tach_options_init(&opt.tach_opt, (int)a->ppr);
    opt.tach_opt.tape_correction = a->tape_correction;
    opt.tach_opt.policy = a->repair ? GB_PULSES_REPAIR : GB_PULSES_REFUSE;
    opt.tach_opt.edges.polarity = a->falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
    opt.tach_opt.edges.threshold = a->threshold;
    opt.samples_per_rev = (size_t)a->samples_per_rev;
    opt.mesh_order = (size_t)a->mesh_order;
    opt.channels = (const char *const *)a->channels;
    opt.n_channels = a->n_channels;
    opt.keep_angle_signals = keep_angle_signals;
    /* straight from the file: only the tach and the channels processed are read, an
     * HDF5 recording's channels a chunk at a time */
    const gb_read_options ro = { .format = GB_FORMAT_AUTO, .names = a->names };
    gb_chain_result *res = gb_chain_run_file(a->rec, &ro, &opt);
    if (res == NULL) {
        /* the library's "give the pulses per revolution" is --ppr here */
        if (a->ppr == 0 && gb_error_code() == GB_EINVAL && strstr(gb_error_message(), "has no ppr attribute"))
            return cli_usage(cmd, "tach channel '%s' has no ppr attribute: give --ppr N", a->tach);
        return cli_fail(cmd, gb_error_code(), NULL);
    }
    const gb_pulse_report *pr = gb_tach_report(res->tach);
    if (pr != NULL && (pr->missing > 0 || pr->extra > 0))
        fprintf(stderr, "gearbench %s: tach '%s': repaired %zu missing and %zu extra pulses "
                        "(first at %.6g s)\n", cmd, a->tach, pr->missing, pr->extra, pr->first_bad_time);
    if (a->tape_correction)
        fprintf(stderr, "gearbench %s: tach '%s': tape geometry estimated from this recording; it "
                        "removes everything synchronous with this shaft from its own angle\n",
                cmd, a->tach);
    *res_out = res;
    return 0;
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
