/* `gearbench ias`: instantaneous angular speed from a tach channel (SPEC 3.1-3.3; section
 * 7 fixes the JSON): pulse edges (or an edge list, or an angle channel), the pulse check,
 * the optional tape correction, and the elapsed-time speed of every pulse interval. */
#include "cli.h"

#include "gearbench/output.h"
#include "gearbench/tach.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char usage_text[] =
    "usage: gearbench ias REC --tach CH [--ppr N] [--tape-correction] [--json]\n"
    "                     [--threshold V] [--hysteresis F] [--falling] [--linear]\n"
    "                     [--sinc-taps N] [--repair] [--tolerance F]\n"
    "                     [--edges | --angle [--counts-per-rev C]] [--names a,b,c]\n"
    "                     [-o OUT.h5|OUT.csv]\n"
    "\n"
    "Instantaneous angular speed of the shaft of tach channel CH, one value per pulse\n"
    "interval: the elapsed time between two edges and the angle between them (2 pi / ppr,\n"
    "or the tape's estimated stripe angles with --tape-correction). Edge times are\n"
    "refined to ~1e-5 sample by reconstructing the band-limited edge (windowed sinc +\n"
    "Newton); missing and extra pulses are refused unless --repair is given.\n"
    "\n"
    "options:\n"
    "  --tach CH            the tach channel (required)\n"
    "  --ppr N              edges per revolution (default: the channel's ppr attribute;\n"
    "                       with --angle: knots per revolution, default the attribute or 64)\n"
    "  --tape-correction    estimate the zebra tape's stripe angles from this recording\n"
    "                       (Resor et al.): removes the butt-joint spike, and with it\n"
    "                       everything synchronous with the shaft (SPEC 3.2)\n"
    "  --threshold V        edge threshold in the channel's unit (default: midway\n"
    "                       between its two levels)\n"
    "  --hysteresis F       fraction of the pulse span, [0, 0.5) (default 0.1)\n"
    "  --falling            use falling edges (default rising)\n"
    "  --linear             linear crossing between two samples instead of the\n"
    "                       band-limited reconstruction (biased; for comparison)\n"
    "  --sinc-taps N        reconstruction taps on each side, [4, 64] (default 32)\n"
    "  --repair             insert missing pulses and drop extra ones (default: refuse\n"
    "                       them, exit 65 naming the time)\n"
    "  --tolerance F        pulse check: an interval off its neighbours' median by more\n"
    "                       than F is irregular, (0, 0.5) (default 0.35)\n"
    "  --edges              CH holds edge times in s (an edge list), not a pulse train\n"
    "  --angle              CH holds a cumulative shaft angle in rad (an encoder)\n"
    "  --counts-per-rev C   with --angle: CH holds encoder counts, C per revolution\n"
    "  --names a,b,c        channel names of an audio-file recording\n"
    "  --json               print {\"pulses\": P, \"mean_rpm\": r, \"missing_pulses\": m,\n"
    "                       \"time_s\": [..], \"rpm\": [..], \"extra_pulses\": e,\n"
    "                       \"tape_corrected\": true|false, \"ppr\": N, \"tach\": CH,\n"
    "                       \"edge_method\": \"sinc\"|\"linear\"|\"edge-list\"|\"angle\",\n"
    "                       \"stripe_angles_deg\": [N] (with --tape-correction)}\n"
    "                       time_s[i] is the midpoint of interval i, rpm[i] its speed\n"
    "  -o, --output FILE    write the IAS as a recording (.csv: CSV, else HDF5) with\n"
    "                       channels ias_time_s (s) and ias_rpm (rpm), one sample per\n"
    "                       pulse interval: the IAS is not uniformly sampled, so their\n"
    "                       'sample_rate' is 1 (CSV's time_s column is the interval\n"
    "                       number); meta: domain = \"pulse-interval\", tach, ppr,\n"
    "                       mean_rpm, missing_pulses, extra_pulses\n"
    "  -h, --help           this text\n"
    "\n"
    "Without --json, prints a summary line and a table 'time_s rpm' (with -o, the\n"
    "summary line only).\n"
    "\n"
    "example:\n"
    "  gearbench ias bench/1200rpm_4Nm.h5 --tach tach_worm --ppr 25 --tape-correction --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option or unknown channel, 65 bad data (NaN, no pulses,\n"
    "missing/extra pulses refused, too short), 66 missing or unreadable input, 73 cannot\n"
    "create the output, 74 I/O error\n";

enum { OPT_TACH = 0x100, OPT_PPR, OPT_TAPE, OPT_THRESHOLD, OPT_HYST, OPT_FALLING, OPT_LINEAR,
       OPT_TAPS, OPT_REPAIR, OPT_TOL, OPT_EDGES, OPT_ANGLE, OPT_CPR, OPT_NAMES, OPT_JSON };

static const struct option longopts[] = {
    {"tach", required_argument, NULL, OPT_TACH},
    {"ppr", required_argument, NULL, OPT_PPR},
    {"tape-correction", no_argument, NULL, OPT_TAPE},
    {"threshold", required_argument, NULL, OPT_THRESHOLD},
    {"hysteresis", required_argument, NULL, OPT_HYST},
    {"falling", no_argument, NULL, OPT_FALLING},
    {"linear", no_argument, NULL, OPT_LINEAR},
    {"sinc-taps", required_argument, NULL, OPT_TAPS},
    {"repair", no_argument, NULL, OPT_REPAIR},
    {"tolerance", required_argument, NULL, OPT_TOL},
    {"edges", no_argument, NULL, OPT_EDGES},
    {"angle", no_argument, NULL, OPT_ANGLE},
    {"counts-per-rev", required_argument, NULL, OPT_CPR},
    {"names", required_argument, NULL, OPT_NAMES},
    {"json", no_argument, NULL, OPT_JSON},
    {"output", required_argument, NULL, 'o'},
    {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}
};

static int write_output(const char *path, const gb_tach *t, const char *tach, const double *tm,
                        const double *rpm, size_t n)
{
    gb_recording *out = gb_recording_create();
    if (out == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    const gb_pulse_report *r = gb_tach_report(t);
    int rc = gb_recording_add(out, "ias_time_s", "s", 1.0, tm, n);
    if (rc == GB_OK)
        rc = gb_recording_add(out, "ias_rpm", "rpm", 1.0, rpm, n);
    if (rc == GB_OK)
        rc = gb_recording_set_meta_string(out, "domain", "pulse-interval");
    if (rc == GB_OK)
        rc = gb_recording_set_meta_string(out, "tach", tach);
    if (rc == GB_OK)
        rc = gb_recording_set_meta_number(out, "ppr", gb_tach_ppr(t));
    if (rc == GB_OK)
        rc = gb_recording_set_meta_number(out, "mean_rpm", gb_tach_mean_rpm(t));
    if (rc == GB_OK)
        rc = gb_recording_set_meta_number(out, "missing_pulses", (double)r->missing);
    if (rc == GB_OK)
        rc = gb_recording_set_meta_number(out, "extra_pulses", (double)r->extra);
    if (rc == GB_OK) {
        gb_write_options wo = { .format = cli_output_format(path), .float32 = 0, .deflate_level = -1 };
        rc = gb_recording_write(out, path, &wo);
    }
    gb_recording_destroy(out);
    return rc;
}

static json_t *ias_json(const gb_tach *t, const char *tach, const char *method, const double *tm,
                        const double *rpm, size_t n)
{
    const gb_pulse_report *r = gb_tach_report(t);
    json_t *doc = json_object();
    json_t *jt = gb_json_doubles(tm, n), *jr = gb_json_doubles(rpm, n);
    if (doc == NULL || jt == NULL || jr == NULL) {
        json_decref(doc);
        json_decref(jt);
        json_decref(jr);
        return NULL;
    }
    json_object_set_new(doc, "pulses", json_integer((json_int_t)gb_tach_edge_count(t)));
    json_object_set_new(doc, "mean_rpm", json_real(gb_tach_mean_rpm(t)));
    json_object_set_new(doc, "missing_pulses", json_integer((json_int_t)r->missing));
    json_object_set_new(doc, "time_s", jt);
    json_object_set_new(doc, "rpm", jr);
    json_object_set_new(doc, "extra_pulses", json_integer((json_int_t)r->extra));
    const double *st = gb_tach_stripe_angles(t);
    json_object_set_new(doc, "tape_corrected", json_boolean(st != NULL));
    json_object_set_new(doc, "ppr", json_integer(gb_tach_ppr(t)));
    json_object_set_new(doc, "tach", json_string(tach));
    json_object_set_new(doc, "edge_method", json_string(method));
    if (st != NULL) {
        size_t P = (size_t)gb_tach_ppr(t);
        double *deg = malloc(P * sizeof *deg);
        if (deg == NULL) {
            json_decref(doc);
            return NULL;
        }
        for (size_t j = 0; j < P; j++)
            deg[j] = st[j] * 180.0 / M_PI;
        json_object_set_new(doc, "stripe_angles_deg", gb_json_doubles(deg, P));
        free(deg);
    }
    return doc;
}

static int run_ias(int argc, char **argv)
{
    const char *cmd = "ias";
    const char *tach = NULL, *names = NULL, *output = NULL;
    long ppr = 0, taps = 32;
    double threshold = NAN, hyst = 0.1, tol = 0.35, cpr = 0.0;
    int tape = 0, falling = 0, linear = 0, repair = 0, edges = 0, angle = 0, json = 0, have_cpr = 0;
    int c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":o:h", longopts, NULL)) != -1) {
        int r = GB_OK;
        switch (c) {
        case OPT_TACH: tach = optarg; break;
        case OPT_PPR: r = cli_parse_int("--ppr", optarg, 1, 1000000, &ppr); break;
        case OPT_TAPE: tape = 1; break;
        case OPT_THRESHOLD: r = cli_parse_double("--threshold", optarg, -1e300, 1e300, &threshold); break;
        case OPT_HYST:
            r = cli_parse_double("--hysteresis", optarg, 0.0, 0.5, &hyst);
            if (r == GB_OK && hyst >= 0.5)
                r = gb_error_set(GB_EINVAL, "--hysteresis: '%s' is not in [0, 0.5)", optarg);
            break;
        case OPT_FALLING: falling = 1; break;
        case OPT_LINEAR: linear = 1; break;
        case OPT_TAPS: r = cli_parse_int("--sinc-taps", optarg, 4, 64, &taps); break;
        case OPT_REPAIR: repair = 1; break;
        case OPT_TOL:
            r = cli_parse_double("--tolerance", optarg, 0.0, 0.5, &tol);
            if (r == GB_OK && !(tol > 0.0 && tol < 0.5))
                r = gb_error_set(GB_EINVAL, "--tolerance: '%s' is not in (0, 0.5)", optarg);
            break;
        case OPT_EDGES: edges = 1; break;
        case OPT_ANGLE: angle = 1; break;
        case OPT_CPR:
            r = cli_parse_double("--counts-per-rev", optarg, 1.0, 1e12, &cpr);
            have_cpr = 1;
            break;
        case OPT_NAMES: names = optarg; break;
        case OPT_JSON: json = 1; break;
        case 'o': output = optarg; break;
        case 'h': return 0;
        case ':': return cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default: return cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
        if (r != GB_OK)
            return cli_usage(cmd, "%s", gb_error_message());
    }
    if (optind >= argc)
        return cli_usage(cmd, "no recording given");
    if (argc - optind > 1)
        return cli_usage(cmd, "one recording only ('%s' is extra)", argv[optind + 1]);
    const char *path = argv[optind];
    if (tach == NULL)
        return cli_usage(cmd, "--tach CH is required");
    if (edges && angle)
        return cli_usage(cmd, "--edges and --angle exclude each other");
    if (have_cpr && !angle)
        return cli_usage(cmd, "--counts-per-rev needs --angle");
    if (angle && (tape || repair))
        return cli_usage(cmd, "an angle channel is taken as exact: no --tape-correction or --repair");
    if (output != NULL) {
        char *in = realpath(path, NULL), *out = realpath(output, NULL);
        int same = in != NULL && out != NULL && strcmp(in, out) == 0;
        free(in);
        free(out);
        if (same)
            return cli_usage(cmd, "-o '%s' is the input recording; refusing to overwrite it", output);
    }

    int exit_code = 0;
    const char *load[1] = { tach };
    gb_recording *rec = cli_read_recording(cmd, path, names, load, 1, &exit_code);
    if (rec == NULL)
        return exit_code;
    gb_channel ch;
    if (gb_recording_get(rec, tach, &ch) != GB_OK) {
        exit_code = cli_fail(cmd, gb_error_code(), NULL);
        gb_recording_destroy(rec);
        return exit_code;
    }
    if (ppr == 0)
        ppr = ch.ppr > 0 ? ch.ppr : angle ? 64 : 0;
    if (ppr == 0) {
        gb_recording_destroy(rec);
        return cli_usage(cmd, "channel '%s' has no ppr attribute: give --ppr N", tach);
    }
    gb_tach_options to;
    gb_tach_options_init(&to, (int)ppr);
    to.edges.threshold = threshold;
    to.edges.hysteresis = hyst;
    to.edges.polarity = falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
    to.edges.method = linear ? GB_EDGE_LINEAR : GB_EDGE_SINC;
    to.edges.sinc_half_width = (int)taps;
    to.policy = repair ? GB_PULSES_REPAIR : GB_PULSES_REFUSE;
    to.tolerance = tol;
    to.tape_correction = tape;
    gb_tach *t;
    const char *method;
    if (edges) {
        t = gb_tach_from_edges(ch.data, ch.length, &to);
        method = "edge-list";
    } else if (angle) {
        t = gb_tach_from_angle(ch.data, ch.length, ch.sample_rate, cpr, &to);
        method = "angle";
    } else {
        t = gb_tach_from_pulses(ch.data, ch.length, ch.sample_rate, &to);
        method = linear ? "linear" : "sinc";
    }
    if (t == NULL) {
        gb_error_prefix("channel '%s': ", tach);
        exit_code = cli_fail(cmd, gb_error_code(), NULL);
        gb_recording_destroy(rec);
        return exit_code;
    }
    double *tm = NULL, *rpm = NULL;
    size_t n = 0;
    int rc = gb_tach_ias(t, &tm, &rpm, &n);
    if (rc == GB_OK && output != NULL)
        rc = write_output(output, t, tach, tm, rpm, n);
    if (rc != GB_OK) {
        exit_code = cli_fail(cmd, rc, NULL);
    } else if (json) {
        exit_code = cli_print_json(cmd, ias_json(t, tach, method, tm, rpm, n));
    } else {
        const gb_pulse_report *r = gb_tach_report(t);
        printf("# tach '%s': %zu pulses (%d per revolution), mean %.4f rpm, %zu missing, %zu extra%s\n",
               tach, gb_tach_edge_count(t), gb_tach_ppr(t), gb_tach_mean_rpm(t), r->missing,
               r->extra, gb_tach_stripe_angles(t) != NULL ? ", tape corrected" : "");
        if (output == NULL) {   /* with -o the data go to the file */
            printf("time_s rpm\n");
            for (size_t i = 0; i < n; i++)
                printf("%.9f %.6f\n", tm[i], rpm[i]);
        }
        exit_code = cli_finish_stdout(cmd);
    }
    free(tm);
    free(rpm);
    gb_tach_destroy(t);
    gb_recording_destroy(rec);
    return exit_code;
}

const gb_command gb_cmd_ias = { "ias", "instantaneous angular speed from a tach channel",
                                usage_text, run_ias };
