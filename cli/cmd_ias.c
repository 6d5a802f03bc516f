/* `gearbench ias`: instantaneous angular speed from a tach channel (docs/tach.md; section
 * 7 fixes the JSON): pulse edges (or an edge list, or an angle channel), the pulse check,
 * the optional tape correction, and the elapsed-time speed of every pulse interval. */
#include "cli.h"
#include "tach_cli.h"

#include "gearbench/output.h"
#include "gearbench/chain.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Instantaneous angular speed of the shaft of tach channel CH, one value per pulse\n"
    "interval: the elapsed time between two edges and the angle between them (2 pi / ppr,\n"
    "or the tape's estimated stripe angles with --tape-correction). Edge times are\n"
    "refined to ~1e-5 sample by reconstructing the band-limited edge (windowed sinc +\n"
    "Newton); missing and extra pulses are refused unless --repair-pulses is given.\n";

static const char epilog[] =
    "output: --json prints {\"pulses\": P, \"mean_rpm\": r, \"missing_pulses\": m, \"time_s\":\n"
    "[..], \"rpm\": [..], \"extra_pulses\": e, \"uneven_lines\": u (irregular intervals taken\n"
    "for the code wheel's own lines: they repeat one revolution away), \"tape_corrected\":\n"
    "true|false, \"ppr\": N, \"tach\": CH, \"edge_method\": \"sinc\"|\"linear\"|\"edge-list\"|\n"
    "\"angle\", \"stripe_angles_deg\": [N] (with --tape-correction), \"revolutions\": R (whole\n"
    "revolutions between the first and last edge), \"first_edge_s\", \"last_edge_s\",\n"
    "\"repairs\": [{\"time_s\": t, \"kind\": \"inserted\"|\"removed\"}]}; time_s[i] is the\n"
    "midpoint of interval i, rpm[i] its speed; times are s from the recording's first\n"
    "sample (also with --from). -o FILE writes the IAS as a recording (.csv: CSV, else\n"
    "HDF5) with channels ias_time_s (s) and ias_rpm (rpm), one sample per pulse\n"
    "interval: the IAS is not uniformly sampled, so their 'sample_rate' is 1 (CSV's\n"
    "time_s column is the interval number); meta: domain = \"pulse-interval\", tach, ppr,\n"
    "mean_rpm, missing_pulses, extra_pulses.\n"
    "\n"
    "Without --json, prints a summary line, the revolutions used, every pulse repair\n"
    "and a table 'time_s rpm' (with -o, the summary lines only).\n"
    "\n"
    "example:\n"
    "  gearbench ias bench/1200rpm_4Nm.h5 --tach tach_worm --ppr 25 --tape-correction --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, unknown channel or a --ppr that contradicts the\n"
    "channel's attribute, 65 bad data (NaN, no pulses, missing/extra pulses refused,\n"
    "too short), 66 missing or unreadable input, 73 cannot create the output, 74 I/O\n"
    "error\n";

typedef struct ias_args {
    const char *rec;
    long taps;
    int linear;
    cli_output out;
    tach_cli t;
    read_cli r;
} ias_args;

static const cli_option options[] = {
    CLI_GROUP(ias_args, t, tach_cli_table, "", 0),
    CLI_FLAG("linear", 0, ias_args, linear,
             "linear crossing between two samples instead of the band-limited reconstruction "
             "(biased; for comparison)"),
    CLI_INT("sinc-taps", 0, ias_args, taps, 4, 64, 0, "N", "reconstruction taps on each side (default 32)"),
    CLI_GROUP(ias_args, r, read_cli_table, "", 0),
    CLI_GROUP(ias_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("REC", ias_args, rec, 0, "no recording given", "the recording holding the tach"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_ias;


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
                        const double *rpm, size_t n, double offset)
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
    gb_json_set(doc, "pulses", json_integer((json_int_t)gb_tach_edge_count(t)));
    gb_json_set(doc, "mean_rpm", json_real(gb_tach_mean_rpm(t)));
    gb_json_set(doc, "missing_pulses", json_integer((json_int_t)r->missing));
    gb_json_set(doc, "time_s", jt);
    gb_json_set(doc, "rpm", jr);
    gb_json_set(doc, "extra_pulses", json_integer((json_int_t)r->extra));
    gb_json_set(doc, "uneven_lines", json_integer((json_int_t)r->uneven));
    const double *st = gb_tach_stripe_angles(t);
    gb_json_set(doc, "tape_corrected", json_boolean(st != NULL));
    gb_json_set(doc, "ppr", json_integer(gb_tach_ppr(t)));
    gb_json_set(doc, "tach", gb_json_text(tach));
    gb_json_set(doc, "edge_method", gb_json_text(method));
    if (st != NULL) {
        size_t P = (size_t)gb_tach_ppr(t);
        double *deg = malloc(P * sizeof *deg);
        if (deg == NULL) {
            json_decref(doc);
            return NULL;
        }
        for (size_t j = 0; j < P; j++)
            deg[j] = st[j] * 180.0 / M_PI;
        gb_json_set(doc, "stripe_angles_deg", gb_json_doubles(deg, P));
        free(deg);
    }
    size_t ne = gb_tach_edge_count(t);
    const double *et = gb_tach_edge_times(t);
    if (tach_cli_json_span(doc, ne > 0 ? (ne - 1) / (size_t)gb_tach_ppr(t) : 0, ne ? et[0] : NAN,
                           ne ? et[ne - 1] : NAN, r, offset) != GB_OK) {
        json_decref(doc);
        return NULL;
    }
    return doc;
}

static int run_ias(int argc, char **argv)
{
    const char *cmd = "ias";
    ias_args a = { .taps = 32 };
    tach_cli_init(&a.t, "");
    read_cli_init(&a.r);
    int exit_code = cli_parse(&gb_cmd_ias, argc, argv, &a);
    if (exit_code != 0) {
        read_cli_free(&a.r);
        return exit_code < 0 ? 0 : exit_code;
    }
    const char *output = a.out.path;
    long taps = a.taps;
    int linear = a.linear, json = a.out.json;
    tach_cli tc = a.t;
    read_cli rc_opt = a.r;
    const char *path = a.rec;
    const char *tach = tc.channel;
    if (tach == NULL)
        exit_code = cli_usage(cmd, "no tach: give --tach CH (or --edges CH, --angle CH)");
    else if ((exit_code = tach_cli_check(cmd, &tc)) == 0 && (exit_code = read_cli_check(cmd, &rc_opt)) == 0 &&
             output != NULL) {
        char *in = realpath(path, NULL), *out = realpath(output, NULL);
        int same = in != NULL && out != NULL && strcmp(in, out) == 0;
        free(in);
        free(out);
        if (same)
            exit_code = cli_usage(cmd, "-o '%s' is the input recording; refusing to overwrite it", output);
    }
    if (exit_code != 0) {
        read_cli_free(&rc_opt);
        return exit_code;
    }

    const char *load[1] = { tach };
    /* a pulse train is read a window at a time (only its edges are kept); edge lists
     * and angle channels whole */
    gb_recording *rec = NULL;
    gb_recording_file *file = NULL;
    gb_channel ch;
    if (tc.source == GB_TACH_PULSES) {
        gb_read_options ro;
        read_cli_to_options(&rc_opt, &ro);
        ro.channels = load;
        ro.n_channels = 1;
        if ((file = gb_recording_file_open(path, &ro)) == NULL) {
            exit_code = cli_fail(cmd, gb_error_code(), NULL);
            read_cli_free(&rc_opt);
            return exit_code;
        }
    } else if ((rec = read_cli_read(cmd, &rc_opt, path, load, 1, &exit_code)) == NULL) {
        read_cli_free(&rc_opt);
        return exit_code;
    }
    int ppr = 0;
    if ((file != NULL ? gb_recording_file_channel(file, 0, &ch) : gb_recording_get(rec, tach, &ch)) != GB_OK) {
        exit_code = cli_fail(cmd, gb_error_code(), NULL);
    } else {
        /* an angle channel's ppr is its knots per revolution: no attribute to contradict */
        int angle = tc.source == GB_TACH_ANGLE;
        exit_code = tach_cli_resolve_ppr(cmd, &tc, angle ? 0 : ch.ppr,
                                         angle ? (ch.ppr > 0 ? ch.ppr : 64) : 0, &ppr);
    }
    if (exit_code != 0) {
        gb_recording_destroy(rec);
        gb_recording_file_close(file);
        read_cli_free(&rc_opt);
        return exit_code;
    }
    gb_tach_options to;
    tach_cli_to_tach_options(&tc, ppr, &to);
    to.edges.method = linear ? GB_EDGE_LINEAR : GB_EDGE_SINC;
    to.edges.sinc_half_width = (int)taps;
    const char *method = tach_cli_method(&tc, &to);
    double offset = 0.0;
    gb_tach *t = NULL;
    if (file != NULL) {
        /* tach_cli_build's span and messages */
        read_cli r = { .from_s = rc_opt.from_s, .to_s = rc_opt.to_s };
        size_t a, b;
        read_cli_span(&r, ch.sample_rate, ch.length, &a, &b);
        offset = (double)a / ch.sample_rate;
        if ((t = gb_tach_from_file_pulses(file, 0, a, b - a, &to)) == NULL) {
            if (rc_opt.from_s > 0.0 || isfinite(rc_opt.to_s))
                gb_error_prefix("channel '%s' from %g s to %g s: ", ch.name, rc_opt.from_s, rc_opt.to_s);
            else
                gb_error_prefix("channel '%s': ", ch.name);
        }
    } else {
        t = tach_cli_build(&tc, &ch, ppr, &to, rc_opt.from_s, rc_opt.to_s, &offset);
    }
    if (t == NULL) {
        exit_code = cli_fail(cmd, gb_error_code(), NULL);
        gb_recording_file_close(file);
        gb_recording_destroy(rec);
        read_cli_free(&rc_opt);
        return exit_code;
    }
    double *tm = NULL, *rpm = NULL;
    size_t n = 0;
    int rc = gb_tach_ias(t, &tm, &rpm, &n);
    for (size_t i = 0; rc == GB_OK && i < n; i++)
        tm[i] += offset;   /* on the recording's clock */
    if (rc == GB_OK && output != NULL)
        rc = write_output(output, t, tach, tm, rpm, n);
    if (rc != GB_OK) {
        exit_code = cli_fail(cmd, rc, NULL);
    } else if (json) {
        exit_code = cli_print_json(cmd, ias_json(t, tach, method, tm, rpm, n, offset));
    } else {
        const gb_pulse_report *r = gb_tach_report(t);
        printf("# tach '%s': %zu pulses (%d per revolution), mean %.4f rpm, %zu missing, %zu extra%s\n",
               tach, gb_tach_edge_count(t), gb_tach_ppr(t), gb_tach_mean_rpm(t), r->missing,
               r->extra, gb_tach_stripe_angles(t) != NULL ? ", tape corrected" : "");
        size_t ne = gb_tach_edge_count(t);
        const double *et = gb_tach_edge_times(t);
        char label[300];
        snprintf(label, sizeof label, "# tach '%s'", tach);
        tach_cli_print_span(label, ne > 0 ? (ne - 1) / (size_t)gb_tach_ppr(t) : 0, et[0], et[ne - 1], r,
                            offset);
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
    gb_recording_file_close(file);
    read_cli_free(&rc_opt);
    return exit_code;
}

const gb_command gb_cmd_ias = {
    .name = "ias", .summary = "instantaneous angular speed from a tach channel",
    .synopsis = "REC --tach CH | --edges CH | --angle CH [options]", .description = description,
    .options = options, .positionals = positionals, .epilog = epilog, .run = run_ias };
