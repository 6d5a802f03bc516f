/* `gearbench orders`: order spectrum (amplitude and phase) of angle-domain signals —
 * a TSA or resampled recording written by `tsa -o` / `resample -o`, or straight from
 * a time recording through the chain with --tach (docs/angle.md). */
#include "angle_cli.h"
#include "cli.h"

#include "gearbench/output.h"
#include "gearbench/chain.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Order spectrum of each channel: single-sided peak amplitude and phase of every\n"
    "order of its TSA, so that A cos(k theta + phi) gives amplitude A and phase phi at\n"
    "order k (order 0: the mean); the index is the amplitude at the mesh order.\n"
    "\n"
    "Without --tach, REC is an angle-domain recording (`gearbench tsa -o` or\n"
    "`gearbench resample -o`; any recording with meta domain = \"angle\"): a channel's\n"
    "'sample_rate' is its samples per revolution S (even, >= 4) and its length a\n"
    "whole number of revolutions, which are averaged first. With --tach, REC is a\n"
    "time recording and goes through the chain of `gearbench tsa` (same options).\n";

static const char epilog[] =
    "output: --json prints {\"channels\": {\"NAME\": {\"orders\": [..], \"phase_deg\": [..],\n"
    "\"index\": A, \"samples_per_rev\": S, \"revolutions\": R}}}; with --tach also\n"
    "\"revolutions\", \"first_edge_s\", \"last_edge_s\" and \"repairs\": [{\"time_s\",\n"
    "\"kind\"}] at the top. --channels defaults to all but pulse channels and\n"
    "'time_at_angle_s'; --max-order K lists orders 0..K (default and at most S/2 - 1).\n"
    "--samples-per-rev, --max-speed-variation, the tach options and --from/--to apply\n"
    "with --tach only.\n"
    "\n"
    "Without --json, prints one table per channel: order, amplitude, phase_deg.\n"
    "\n"
    "examples:\n"
    "  gearbench tsa run.h5 --tach tach_worm --ppr 25 -o tsa.h5\n"
    "  gearbench orders tsa.h5 --max-order 5\n"
    "  gearbench orders run.h5 --tach tach_worm --ppr 25 --channels acc_worm_y --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, unknown channel or a channel that is not in the\n";

#define ORDERS_OPTIONS (ANGLE_OPT_ALWAYS | ANGLE_OPT_MESH | ANGLE_OPT_MAX_ORDER | ANGLE_OPT_MAX_SPEED | \
                        ANGLE_OPT_JOBS)
static const cli_option options[] = { CLI_INCLUDE(angle_cli_table, ORDERS_OPTIONS), CLI_END_OPTIONS };
static const cli_positional positionals[] = {
    CLI_ARG("REC", angle_args, rec, 0, "no recording given",
            "an angle-domain recording, or with --tach a time recording"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_orders;

typedef struct spectrum {
    const char *name;
    size_t S, revolutions;
    double *amp, *phase; /* [S/2] */
    double index;
} spectrum;

static void free_spectra(spectrum *sp, size_t n)
{
    for (size_t i = 0; sp != NULL && i < n; i++) {
        free(sp[i].amp);
        free(sp[i].phase);
    }
    free(sp);
}

/* orders (and phases) of a TSA of S samples */
static int spectrum_of(const double *tsa, size_t S, spectrum *sp)
{
    sp->S = S;
    sp->amp = malloc(S / 2 * sizeof *sp->amp);
    sp->phase = malloc(S / 2 * sizeof *sp->phase);
    if (sp->amp == NULL || sp->phase == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    gb_orders *o = gb_orders_create(S);
    if (o == NULL)
        return gb_error_code();
    int rc = gb_orders_execute(o, tsa, sp->amp, sp->phase);
    gb_orders_destroy(o);
    return rc;
}

static int is_selected(const angle_args *a, const gb_channel *ch)
{
    if (a->channels != NULL) {
        for (size_t i = 0; i < a->n_channels; i++)
            if (strcmp(a->channels[i], ch->name) == 0)
                return 1;
        return 0;
    }
    return ch->ppr == 0 && strcmp(ch->name, "time_at_angle_s") != 0;
}

/* angle-domain recording: TSA over its revolutions, then orders */
static int from_angle_domain(const angle_args *a, gb_recording **rec_out, spectrum **out, size_t *n_out)
{
    int rc = 0;
    gb_recording *rec = read_cli_read("orders", &a->r, a->rec, (const char *const *)a->channels,
                                     a->n_channels, &rc);
    if (rec == NULL)
        return rc;
    *rec_out = rec;
    const char *domain = NULL;
    if (gb_recording_get_meta_string(rec, "domain", &domain) != GB_OK || strcmp(domain, "angle") != 0)
        return cli_usage("orders", "'%s' is not an angle-domain recording (it has no meta domain = "
                                   "\"angle\", as `tsa -o` and `resample -o` write); give --tach to "
                                   "process a time recording", a->rec);
    size_t total = gb_recording_count(rec), n = 0;
    spectrum *sp = calloc(total > 0 ? total : 1, sizeof *sp);
    double *tsa = NULL;
    if (sp == NULL)
        return cli_fail("orders", GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < total; i++) {
        gb_channel ch;
        gb_recording_channel(rec, i, &ch);
        if (!is_selected(a, &ch))
            continue;
        double r = ch.sample_rate;
        if (!(r >= 4.0 && r <= (double)(1 << 24) && r == floor(r) && fmod(r, 2.0) == 0.0)) {
            rc = cli_usage("orders", "channel '%s' is not in the angle domain: its sample rate %g is "
                                     "not an even number of samples per revolution; give --tach to "
                                     "process a time recording", ch.name, r);
            break;
        }
        size_t S = (size_t)r;
        if (ch.length < S || ch.length % S != 0) {
            rc = cli_fail("orders", GB_EDATA, "channel '%s': %zu samples are not whole revolutions of %zu",
                          ch.name, ch.length, S);
            break;
        }
        if ((size_t)a->mesh_order >= S / 2) {
            rc = cli_usage("orders", "--mesh-order %ld is not below S/2 = %zu of channel '%s'",
                           a->mesh_order, S / 2, ch.name);
            break;
        }
        spectrum *s = &sp[n++];
        s->name = ch.name;
        s->revolutions = ch.length / S;
        free(tsa);
        tsa = malloc(S * sizeof *tsa);
        int lr = tsa == NULL ? gb_error_set(GB_ENOMEM, "out of memory")
                             : gb_tsa_compute(ch.data, s->revolutions, S, tsa);
        if (lr == GB_OK)
            lr = spectrum_of(tsa, S, s);
        if (lr != GB_OK) {
            gb_error_prefix("channel '%s': ", ch.name);
            rc = cli_fail("orders", lr, NULL);
            break;
        }
        s->index = s->amp[a->mesh_order];
    }
    free(tsa);
    if (rc != 0) {
        free_spectra(sp, n);
        return rc;
    }
    *out = sp;
    *n_out = n;
    return 0;
}

static int from_time_domain(const angle_args *a, gb_chain_result **res_out, spectrum **out, size_t *n_out)
{
    int rc = angle_run_chain("orders", a, 0, res_out);
    if (rc != 0)
        return rc;
    const gb_chain_result *res = *res_out;
    spectrum *sp = calloc(res->n_channels > 0 ? res->n_channels : 1, sizeof *sp);
    if (sp == NULL)
        return cli_fail("orders", GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < res->n_channels; i++) {
        sp[i].name = res->channels[i].name;
        sp[i].revolutions = res->revolutions;
        if (spectrum_of(res->channels[i].tsa, res->samples_per_rev, &sp[i]) != GB_OK) {
            free_spectra(sp, i + 1);
            return cli_fail("orders", gb_error_code(), NULL);
        }
        sp[i].index = sp[i].amp[res->mesh_order];
    }
    *out = sp;
    *n_out = res->n_channels;
    return 0;
}

static size_t last_order(const angle_args *a, size_t S)
{
    size_t top = S / 2 - 1;
    return a->max_order >= 0 && (size_t)a->max_order < top ? (size_t)a->max_order : top;
}

static json_t *orders_json(const angle_args *a, const gb_chain_result *res, const spectrum *sp, size_t n)
{
    json_t *doc = json_object(), *chans = json_object();
    if (doc == NULL || chans == NULL || (res != NULL && angle_json_span(doc, res) != GB_OK)) {
        json_decref(doc);
        json_decref(chans);
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        size_t m = last_order(a, sp[i].S) + 1;
        double *deg = malloc(m * sizeof *deg);
        json_t *o = json_object(), *amp = gb_json_doubles(sp[i].amp, m);
        if (deg != NULL)
            for (size_t k = 0; k < m; k++)
                deg[k] = sp[i].phase[k] * 180.0 / M_PI;
        json_t *ph = deg != NULL ? gb_json_doubles(deg, m) : NULL;
        free(deg);
        if (o == NULL || amp == NULL || ph == NULL) {
            json_decref(o);
            json_decref(amp);
            json_decref(ph);
            json_decref(chans);
            json_decref(doc);
            return NULL;
        }
        gb_json_set(o, "orders", amp);
        gb_json_set(o, "phase_deg", ph);
        gb_json_set(o, "index", json_real(sp[i].index));
        gb_json_set(o, "samples_per_rev", json_integer((json_int_t)sp[i].S));
        gb_json_set(o, "revolutions", json_integer((json_int_t)sp[i].revolutions));
        gb_json_set(chans, sp[i].name, o);
    }
    gb_json_set(doc, "channels", chans);
    return doc;
}

static void orders_text(const angle_args *a, const spectrum *sp, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        printf("%schannel '%s': %zu revolutions of %zu samples, index (order %ld) %.9g\n",
               i > 0 ? "\n" : "", sp[i].name, sp[i].revolutions, sp[i].S, a->mesh_order, sp[i].index);
        printf("%7s  %16s  %10s\n", "order", "amplitude", "phase_deg");
        for (size_t k = 0; k <= last_order(a, sp[i].S); k++)
            printf("%7zu  %16.9g  %10.4f\n", k, sp[i].amp[k], sp[i].phase[k] * 180.0 / M_PI);
    }
}

static int run_orders(int argc, char **argv)
{
    angle_args a;
    int rc = angle_parse(&gb_cmd_orders, argc, argv, ORDERS_OPTIONS, &a);
    if (rc != 0) {
        angle_args_free(&a);
        return rc < 0 ? 0 : rc;
    }
    gb_recording *rec = NULL;
    gb_chain_result *res = NULL;
    spectrum *sp = NULL;
    size_t n = 0;
    rc = a.tach != NULL ? from_time_domain(&a, &res, &sp, &n) : from_angle_domain(&a, &rec, &sp, &n);
    if (rc == 0) {
        if (a.json) {
            rc = cli_print_json("orders", orders_json(&a, res, sp, n));
        } else {
            if (res != NULL)
                angle_print_span(res, a.tach);
            orders_text(&a, sp, n);
            rc = cli_finish_stdout("orders");
        }
    }
    free_spectra(sp, n);
    gb_chain_result_destroy(res);
    gb_recording_destroy(rec);
    angle_args_free(&a);
    return rc;
}

const gb_command gb_cmd_orders = {
    .name = "orders", .summary = "order spectrum (amplitude, phase) of angle-domain signals",
    .synopsis = "REC [--channels a,b] [--max-order K] [--mesh-order K] [--json]\n"
                "REC --tach CH [--ppr N] [--samples-per-rev S] [options]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run_orders };
