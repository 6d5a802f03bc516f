/* `gearbench ordertrack`: amplitude and phase of chosen orders (integer or fractional)
 * against speed and time, by computed order tracking in the angle domain or by the
 * Vold-Kalman filter (docs/ordertrack.md); the JSON form is fixed (README). */
#include "angle_cli.h"
#include "cli.h"

#include "gearbench/chain.h"
#include "gearbench/ordertrack.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char description[] =
    "Track the orders K (multiples of the reference shaft's speed; integer or fractional,\n"
    "e.g. 1,2,3.57) of every channel over a run-up, a coast-down or any speed law: their\n"
    "amplitude (single-sided peak, in the channel's unit) and phase (degrees, relative\n"
    "to the first analysed edge of stripe 0) against time and speed.\n"
    "\n"
    "--method cot (computed order tracking, the default): the chain's anti-aliased\n"
    "angle-domain signal (docs/angle.md), cut into windows of --window-revs whole\n"
    "revolutions every --hop-revs revolutions, each order read by the Hann-windowed DFT\n"
    "at the exact order; a point per window (its centre time, its mean rpm).\n"
    "\n"
    "--method vk (the second-generation Vold-Kalman filter): the orders' complex\n"
    "envelopes from the time samples, all orders at once (coupled, so close and crossing\n"
    "orders stay apart), with a pass band of --bandwidth (Hz, or % of each order's\n"
    "frequency) and --filter-order poles; tracks at --points-per-s points per second,\n"
    "and with -o FILE.h5|.csv each order's waveform and envelope at every sample.\n";

static const char epilog[] =
    "output: --json prints {\"orders\": [k, ...], \"method\": \"cot\"|\"vk\", \"tach\": CH,\n"
    "\"revolutions\": R, \"samples_per_rev\": S, \"mean_rpm\", \"min_rpm\", \"max_rpm\",\n"
    "\"first_edge_s\", \"last_edge_s\", \"channels\": {NAME: {\"unit\": U, \"time_s\": [...],\n"
    "\"rpm\": [...], \"amplitude\": {\"K\": [...]}, \"phase_deg\": {\"K\": [...]}}}}, K written\n"
    "as given (\"3.57\"). -o FILE.json writes the same document; -o FILE.h5|FILE.csv writes\n"
    "the tracks as channels track_time_s, rpm, NAME.amplitude.K, NAME.phase_deg.K (one sample\n"
    "per point) and, for vk, the channels NAME.order_K (the waveform) and\n"
    "NAME.order_K.envelope at the recording's rate from meta vk_start_s (a CSV holds\n"
    "the tracks only). Without --json: a table per channel of the tracks every\n"
    "--print-every points.\n"
    "\n"
    "examples:\n"
    "  gearbench ordertrack runup.h5 --tach tach --ppr 25 --orders 1,2,3.57 --json\n"
    "  gearbench ordertrack runup.h5 --tach tach --orders 2,2.2 --method vk --bandwidth 1% \\\n"
    "      -o tracks.h5\n"
    "\n"
    "exit codes: 0 ok, 64 bad option (an order <= 0, above S/2 or beyond the recording's\n"
    "band at the fastest speed, a bad --bandwidth, no --tach), unknown channel, 65 bad\n"
    "data (NaN, no pulses, too few revolutions for a window), 66 missing input, 73\n"
    "cannot create the output, 74 I/O error\n";

typedef struct ot_args {
    angle_args a;             /* first: the angle table's offsets are this struct's */
    cli_list orders;
    int method;               /* 0 cot, 1 vk */
    const char *bandwidth;
    long filter_order, window_revs, hop_revs, print_every;
    double points_hz;
    int threads;
} ot_args;

static const char *const methods[] = { "cot", "vk", NULL };

#define OT_ANGLE (ANGLE_OPT_ALWAYS | ANGLE_OPT_OUTPUT | ANGLE_OPT_FLOAT32)
static const cli_option options[] = {
    CLI_SECTION("order tracking (docs/ordertrack.md)"),
    CLI_LIST("orders", ot_args, orders, "K,K",
             "the orders to track, > 0, integer or fractional (1,2,3.57); required"),
    CLI_CHOICE("method", ot_args, method, methods, "cot|vk",
               "computed order tracking in the angle domain (default) or the Vold-Kalman filter"),
    CLI_INT("window-revs", 0, ot_args, window_revs, 1, 65536, 0, "N",
            "cot: whole revolutions per analysis window (default 8; order resolution 1/N)"),
    CLI_INT("hop-revs", 0, ot_args, hop_revs, 1, 65536, 0, "N",
            "cot: revolutions from one window to the next, at most --window-revs (default half of it)"),
    CLI_STRING("bandwidth", 0, ot_args, bandwidth, "BW",
               "vk: the pass band's -3 dB full width, HZ or HZHz (default 2Hz) or PCT% of each order's "
               "frequency"),
    CLI_INT("filter-order", 0, ot_args, filter_order, 1, 3, 0, "P",
            "vk: poles of the filter, the structural equation's difference order (default 1)"),
    CLI_DOUBLE("points-per-s", 0, ot_args, points_hz, 0.0, 1e7, CLI_LO_OPEN, "HZ",
               "vk: points of the amplitude and phase tracks per second (default 100)"),
    CLI_INT("print-every", 0, ot_args, print_every, 1, 1L << 30, 0, "N",
            "text output: print every N-th point (default: about 20 points per channel)"),
    CLI_INCLUDE(angle_cli_table, OT_ANGLE),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("REC", ot_args, a.rec, 0, "no recording given", "the time recording (any format gearbench info reads)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_ordertrack;

/* "2", "2Hz", "2 Hz" -> Hz; "1%" -> percent */
static int parse_bandwidth(const char *s, gb_vk_options *vk)
{
    char *end = NULL;
    double v = strtod(s, &end);
    if (end == s || !isfinite(v) || !(v > 0.0))
        return cli_usage("ordertrack", "--bandwidth: '%s' is not a positive bandwidth: give HZ, HZHz or PCT%%", s);
    while (*end == ' ')
        end++;
    if (*end == '\0' || strcasecmp(end, "hz") == 0) {
        vk->unit = GB_VK_HZ;
    } else if (strcmp(end, "%") == 0) {
        if (v > 100.0)
            return cli_usage("ordertrack", "--bandwidth: '%s' is more than 100 %%", s);
        vk->unit = GB_VK_PERCENT;
    } else {
        return cli_usage("ordertrack", "--bandwidth: '%s' is not a bandwidth: give HZ, HZHz or PCT%% (e.g. 2Hz, "
                         "1%%)", s);
    }
    vk->bandwidth = v;
    return 0;
}

static int parse_orders(const ot_args *o, double **k)
{
    *k = malloc((o->orders.n + 1) * sizeof **k);
    if (*k == NULL)
        return cli_fail("ordertrack", GB_ENOMEM, "out of memory");
    for (size_t j = 0; j < o->orders.n; j++) {
        double v;
        if (cli_parse_double("--orders", o->orders.items[j], -1e300, 1e300, &v) != GB_OK)
            return cli_usage("ordertrack", "--orders: '%s' is not a number", o->orders.items[j]);
        if (!(v > 0.0))
            return cli_usage("ordertrack", "--orders: order %s is not positive (orders are multiples of the "
                             "reference shaft's speed, > 0)", o->orders.items[j]);
        (*k)[j] = v;
    }
    return 0;
}

/* ---- output ---------------------------------------------------------------------------- */
static json_t *doubles_scaled(const double *x, size_t n, size_t stride, double scale)
{
    json_t *a = json_array();
    for (size_t i = 0; a != NULL && i < n; i++) {
        double v = x[i * stride] * scale;
        if (json_array_append_new(a, isfinite(v) ? json_real(v) : json_null()) != 0) {
            json_decref(a);
            return NULL;
        }
    }
    return a;
}

static json_t *track_json(const ot_args *o, const gb_ordertrack_result *res)
{
    json_t *doc = json_object(), *ord = json_array(), *chans = json_object();
    if (doc == NULL || ord == NULL || chans == NULL) {
        json_decref(doc);
        json_decref(ord);
        json_decref(chans);
        return NULL;
    }
    const size_t K = res->n_orders;
    for (size_t j = 0; j < K; j++)
        json_array_append_new(ord, json_real(res->orders[j]));
    gb_json_set(doc, "orders", ord);
    gb_json_set(doc, "method", gb_json_text(methods[o->method]));
    gb_json_set(doc, "tach", gb_json_text(o->a.tach));
    gb_json_set(doc, "revolutions", json_integer((json_int_t)res->revolutions));
    gb_json_set(doc, "samples_per_rev", json_integer((json_int_t)res->samples_per_rev));
    gb_json_set(doc, "mean_rpm", json_real(res->mean_rpm));
    gb_json_set(doc, "min_rpm", json_real(res->min_rpm));
    gb_json_set(doc, "max_rpm", json_real(res->max_rpm));
    gb_json_set(doc, "first_edge_s", json_real(res->first_edge_s));
    gb_json_set(doc, "last_edge_s", json_real(res->last_edge_s));
    for (size_t c = 0; c < res->n_channels; c++) {
        const gb_ordertrack_channel *ch = &res->channels[c];
        json_t *cj = json_object(), *amp = json_object(), *ph = json_object();
        if (cj == NULL || amp == NULL || ph == NULL) {
            json_decref(cj);
            json_decref(amp);
            json_decref(ph);
            json_decref(doc);
            json_decref(chans);
            return NULL;
        }
        gb_json_set(cj, "unit", gb_json_text(ch->unit));
        gb_json_set(cj, "time_s", doubles_scaled(ch->time_s, ch->n_points, 1, 1.0));
        gb_json_set(cj, "rpm", doubles_scaled(ch->rpm, ch->n_points, 1, 1.0));
        for (size_t j = 0; j < K; j++) {
            gb_json_set(amp, o->orders.items[j], doubles_scaled(ch->amplitude + j, ch->n_points, K, 1.0));
            gb_json_set(ph, o->orders.items[j], doubles_scaled(ch->phase + j, ch->n_points, K, 180.0 / M_PI));
        }
        gb_json_set(cj, "amplitude", amp);
        gb_json_set(cj, "phase_deg", ph);
        gb_json_set(chans, ch->name, cj);
    }
    gb_json_set(doc, "channels", chans);
    return doc;
}

/* the tracks (and the vk waveforms) as a recording */
static int track_recording(const ot_args *o, const gb_ordertrack_result *res, int waveforms, gb_recording **out_rec)
{
    gb_recording *out = gb_recording_create();
    if (out == NULL)
        return GB_ENOMEM;
    const size_t K = res->n_orders;
    int rc = GB_OK;
    /* one sample per point: COT per hop revolutions, VK at points-per-s */
    const gb_ordertrack_channel *c0 = &res->channels[0];
    const double rate = o->method == 1 ? o->points_hz : 1.0 / (double)o->hop_revs;
    double *buf = malloc((c0->n_points + 1) * sizeof *buf);
    if (buf == NULL)
        rc = GB_ENOMEM;
    if (rc == GB_OK) rc = gb_recording_add(out, "track_time_s", "s", rate, c0->time_s, c0->n_points);
    if (rc == GB_OK) rc = gb_recording_add(out, "rpm", "rpm", rate, c0->rpm, c0->n_points);
    for (size_t c = 0; rc == GB_OK && c < res->n_channels; c++) {
        const gb_ordertrack_channel *ch = &res->channels[c];
        char name[512];
        for (size_t j = 0; rc == GB_OK && j < K; j++) {
            /* every channel shares the first one's points unless its length differs */
            const size_t np = ch->n_points < c0->n_points ? ch->n_points : c0->n_points;
            for (size_t i = 0; i < np; i++)
                buf[i] = ch->amplitude[i * K + j];
            snprintf(name, sizeof name, "%s.amplitude.%s", ch->name, o->orders.items[j]);
            rc = gb_recording_add(out, name, ch->unit, rate, buf, np);
            for (size_t i = 0; rc == GB_OK && i < np; i++)
                buf[i] = ch->phase[i * K + j] * 180.0 / M_PI;
            snprintf(name, sizeof name, "%s.phase_deg.%s", ch->name, o->orders.items[j]);
            if (rc == GB_OK)
                rc = gb_recording_add(out, name, "deg", rate, buf, np);
            if (rc == GB_OK && waveforms && ch->waveform != NULL) {
                snprintf(name, sizeof name, "%s.order_%s", ch->name, o->orders.items[j]);
                rc = gb_recording_add(out, name, ch->unit, ch->sample_rate, ch->waveform + j * ch->n_samples,
                                      ch->n_samples);
                snprintf(name, sizeof name, "%s.order_%s.envelope", ch->name, o->orders.items[j]);
                if (rc == GB_OK)
                    rc = gb_recording_add(out, name, ch->unit, ch->sample_rate, ch->envelope + j * ch->n_samples,
                                          ch->n_samples);
            }
        }
    }
    free(buf);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "domain", "order_track");
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "method", methods[o->method]);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "reference_tach", o->a.tach);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "theta_start_rad", res->theta_start);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "first_edge_s", res->first_edge_s);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "last_edge_s", res->last_edge_s);
    if (rc == GB_OK && waveforms && c0->waveform != NULL)
        rc = gb_recording_set_meta_number(out, "vk_start_s", (double)c0->first_sample / c0->sample_rate);
    if (rc != GB_OK) {
        gb_recording_destroy(out);
        return rc;
    }
    *out_rec = out;
    return GB_OK;
}

static int write_output(const ot_args *o, const gb_ordertrack_result *res, json_t *doc)
{
    const char *path = o->a.output;
    size_t len = strlen(path);
    if (len >= 5 && strcasecmp(path + len - 5, ".json") == 0) {
        if (gb_json_write_file(doc, path) != GB_OK)
            return cli_fail("ordertrack", gb_error_code(), NULL);
        return 0;
    }
    gb_recording *out = NULL;
    int lr = track_recording(o, res, cli_output_format(path) != GB_FORMAT_CSV, &out);
    if (lr != GB_OK)
        return cli_fail("ordertrack", lr, NULL);
    int rc = angle_write("ordertrack", &o->a, out);
    gb_recording_destroy(out);
    return rc;
}

static void print_text(const ot_args *o, const gb_ordertrack_result *res)
{
    printf("tach '%s': %zu revolutions from %.6g to %.6g s, %.1f to %.1f rpm (mean %.1f), %s\n", o->a.tach,
           res->revolutions, res->first_edge_s, res->last_edge_s, res->min_rpm, res->max_rpm, res->mean_rpm,
           o->method == 1 ? "Vold-Kalman" : "computed order tracking");
    const size_t K = res->n_orders;
    for (size_t c = 0; c < res->n_channels; c++) {
        const gb_ordertrack_channel *ch = &res->channels[c];
        size_t every = o->print_every > 0 ? (size_t)o->print_every : (ch->n_points + 19) / 20;
        if (every < 1)
            every = 1;
        printf("channel '%s' (%s; %zu points)\n  %10s %10s", ch->name, ch->unit[0] ? ch->unit : "no unit",
               ch->n_points, "time_s", "rpm");
        for (size_t j = 0; j < K; j++)
            printf("  %12s %8s", o->orders.items[j], "deg");
        printf("\n");
        for (size_t i = 0; i < ch->n_points; i += every) {
            printf("  %10.4f %10.2f", ch->time_s[i], ch->rpm[i]);
            for (size_t j = 0; j < K; j++)
                printf("  %12.6g %8.2f", ch->amplitude[i * K + j], ch->phase[i * K + j] * 180.0 / M_PI);
            printf("\n");
        }
    }
}

/* ---- the run ------------------------------------------------------------------------------- */
static int check_args(ot_args *o, gb_ordertrack_options *opt)
{
    if (o->orders.n == 0)
        return cli_usage("ordertrack", "no orders: give --orders K,K (e.g. 1,2,3.57)");
    if (o->method == 0 && (o->bandwidth != NULL || o->filter_order != 0 || !isnan(o->points_hz)))
        return cli_usage("ordertrack", "--bandwidth, --filter-order and --points-per-s are for --method vk");
    if (o->method == 1 && (o->window_revs != 0 || o->hop_revs != 0))
        return cli_usage("ordertrack", "--window-revs and --hop-revs are for --method cot");
    gb_cot_options_init(&opt->cot);
    if (o->window_revs != 0) {
        opt->cot.window_revs = (size_t)o->window_revs;
        opt->cot.hop_revs = o->window_revs > 1 ? (size_t)o->window_revs / 2 : 1;
    }
    if (o->hop_revs != 0) {
        if (o->hop_revs > (long)opt->cot.window_revs)
            return cli_usage("ordertrack", "--hop-revs %ld is more than the window (%zu revolutions)", o->hop_revs,
                             opt->cot.window_revs);
        opt->cot.hop_revs = (size_t)o->hop_revs;
    }
    o->hop_revs = (long)opt->cot.hop_revs;
    gb_vk_options_init(&opt->vk);
    int rc = o->bandwidth != NULL ? parse_bandwidth(o->bandwidth, &opt->vk) : 0;
    if (rc != 0)
        return rc;
    if (o->filter_order != 0)
        opt->vk.filter_order = (int)o->filter_order;
    if (isnan(o->points_hz))
        o->points_hz = 100.0;
    opt->vk_points_hz = o->points_hz;
    return 0;
}

static int run_ordertrack(int argc, char **argv)
{
    ot_args o;
    memset(&o, 0, sizeof o);
    o.points_hz = NAN;
    int rc = angle_parse(&gb_cmd_ordertrack, argc, argv, OT_ANGLE | ANGLE_OPT_TACH_REQUIRED, &o.a);
    gb_ordertrack_options opt;
    gb_ordertrack_options_init(&opt);
    double *orders = NULL;
    if (rc == 0)
        rc = check_args(&o, &opt);
    if (rc == 0)
        rc = parse_orders(&o, &orders);
    if (rc == 0)
        rc = angle_check_output("ordertrack", &o.a);
    gb_recording *rec = NULL;
    if (rc == 0) {
        /* the tach and the channels tracked (all when none is named) */
        const char **load = NULL;
        size_t nl = 0;
        if (o.a.channels != NULL) {
            load = malloc((o.a.n_channels + 1) * sizeof *load);
            if (load == NULL)
                rc = cli_fail("ordertrack", GB_ENOMEM, "out of memory");
            for (size_t i = 0; load != NULL && i < o.a.n_channels; i++)
                load[nl++] = o.a.channels[i];
            if (load != NULL)
                load[nl++] = o.a.tach;
        }
        if (rc == 0)
            rec = read_cli_read("ordertrack", &o.a.r, o.a.rec, load, nl, &rc);
        free(load);
    }
    if (rc == 0 && o.a.t.source != GB_TACH_ANGLE) {
        gb_channel tc;
        int ppr = 0;
        if (gb_recording_get(rec, o.a.tach, &tc) != GB_OK)
            rc = cli_fail("ordertrack", gb_error_code(), NULL);
        else if ((rc = tach_cli_resolve_ppr("ordertrack", &o.a.t, tc.ppr, 0, &ppr)) == 0)
            o.a.t.ppr = ppr;
    }
    gb_ordertrack_result *res = NULL;
    if (rc == 0) {
        tach_cli_to_chain(&o.a.t, &opt.chain);
        opt.chain.samples_per_rev = o.a.have_spr ? (size_t)o.a.samples_per_rev : 0;
        opt.chain.channels = (const char *const *)o.a.channels;
        opt.chain.n_channels = o.a.n_channels;
        opt.chain.from_s = o.a.r.from_s;
        opt.chain.to_s = o.a.r.to_s;
        opt.orders = orders;
        opt.n_orders = o.orders.n;
        opt.method = o.method == 1 ? GB_ORDERTRACK_VK : GB_ORDERTRACK_COT;
        opt.keep_waveforms = o.method == 1 && o.a.output != NULL;
        res = gb_ordertrack_run(rec, &opt);
        if (res == NULL)
            rc = cli_fail("ordertrack", gb_error_code(), NULL);
    }
    if (rc == 0) {
        json_t *doc = (o.a.json || (o.a.output != NULL && strlen(o.a.output) >= 5 &&
                                    strcasecmp(o.a.output + strlen(o.a.output) - 5, ".json") == 0))
                          ? track_json(&o, res) : NULL;
        const int want_doc = o.a.json || (o.a.output != NULL && strlen(o.a.output) >= 5 &&
                                          strcasecmp(o.a.output + strlen(o.a.output) - 5, ".json") == 0);
        if (want_doc && doc == NULL)
            rc = cli_fail("ordertrack", GB_ENOMEM, "out of memory");
        if (rc == 0 && o.a.output != NULL)
            rc = write_output(&o, res, doc);
        if (rc == 0 && o.a.json) {
            rc = cli_print_json("ordertrack", doc);
            doc = NULL;
        } else if (rc == 0) {
            print_text(&o, res);
            if (o.a.output != NULL)
                printf("-> '%s'\n", o.a.output);
            rc = cli_finish_stdout("ordertrack");
        }
        json_decref(doc);
    }
    gb_ordertrack_result_destroy(res);
    gb_recording_destroy(rec);
    free(orders);
    cli_list_free(&o.orders);
    angle_args_free(&o.a);
    return rc < 0 ? 0 : rc;
}

const gb_command gb_cmd_ordertrack = {
    .name = "ordertrack", .summary = "amplitude and phase of chosen orders over speed (run-ups; COT or Vold-Kalman)",
    .synopsis = "REC --tach CH --orders K,K [--method cot|vk] [--bandwidth 2Hz|1%] [options] [--json] "
                "[-o OUT.h5|OUT.csv|OUT.json]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run_ordertrack };
