/* `gearbench tsa`: the time synchronous average of every channel over the
 * revolutions of a reference tach, its order spectrum and the mesh-order index
 * (docs/angle.md, section 7 fixes the JSON), optionally written as a recording. */
#include "angle_cli.h"
#include "indicators_cli.h"
#include "cli.h"

#include "gearbench/output.h"
#include "gearbench/chain.h"
#include "gearbench/indicators.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Time synchronous average (TSA) of each channel over the whole revolutions of the\n"
    "shaft of tach channel CH: pulse edges -> shaft angle theta(t) -> anti-aliased,\n"
    "band-limited resampling at S uniform angles per revolution -> mean over the\n"
    "revolutions -> order spectrum (single-sided peak amplitudes) -> index, the\n"
    "amplitude at the mesh order K (1 for the worm of a 1-start worm gear; Z_g over\n"
    "gear revolutions). The TSA starts at the first edge of stripe 0 of the tape.\n"
    "The tach options are the same in ias, te, resample and orders (docs/tach.md).\n";

static const char epilog[] =
    "output: --json prints {\"revolutions\": R, \"samples_per_rev\": S, \"mean_rpm\": r,\n"
    "\"mesh_order\": K, \"tach\": CH, \"channels\": {\"NAME\": {\"tsa\": [S values], \"orders\":\n"
    "[S/2 values: order 0 = mean .. S/2 - 1], \"index\": A, \"indicators\": {the object of\n"
    "`gearbench indicators`, at the mesh order: fm0, fm4, na4, nb4, m6a, m8a, energy_ratio,\n"
    "sideband_level_factor, ser, kurtosis, rms, ...; null (and \"indicators_note\" saying\n"
    "why) for a mesh order below 3}}}, \"first_edge_s\": t0,\n"
    "\"last_edge_s\": t1, \"repairs\": [{\"time_s\": t, \"kind\": \"inserted\"|\"removed\"}]}.\n"
    "-o FILE writes the TSAs as a recording (.csv: CSV, else HDF5; --float32 for HDF5):\n"
    "one channel of S samples per processed channel, same unit, whose 'sample_rate' is\n"
    "S samples per REVOLUTION (so CSV's time_s column is in revolutions); meta: domain =\n"
    "\"angle\", samples_per_rev, revolutions, mean_rpm, reference_tach, theta_start_rad,\n"
    "first_edge_s, last_edge_s. Without --json, prints the revolutions used (count,\n"
    "first and last edge time), every pulse repair with its time, and a table: channel,\n"
    "index and its three largest orders. mean_rpm is the mean speed over the analysed\n"
    "revolutions. --max-speed-variation refuses (exit 65, naming the speed range) a\n"
    "record whose speed varies by more than PCT % peak to peak over the mean (default 10).\n"
    "\n"
    "example:\n"
    "  gearbench tsa bench/1200rpm_4Nm.h5 --tach tach_worm --ppr 25 \\\n"
    "      --channels acc_worm_x,acc_worm_y --from 1 --to 3 --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, unknown channel or a --ppr that contradicts the\n"
    "channel's attribute, 65 bad data (NaN, no pulses, irregular pulses, speed varying\n"
    "more than --max-speed-variation, too short), 66 missing or unreadable input, 73\n"
    "cannot create the output, 74 I/O error\n";

#define TSA_OPTIONS (ANGLE_OPT_ALWAYS | ANGLE_OPT_OUTPUT | ANGLE_OPT_MESH | ANGLE_OPT_FLOAT32 | ANGLE_OPT_MAX_SPEED | \
                     ANGLE_OPT_JOBS)
static const cli_option options[] = { CLI_INCLUDE(angle_cli_table, TSA_OPTIONS), CLI_END_OPTIONS };
static const cli_positional positionals[] = {
    CLI_ARG("REC", angle_args, rec, 0, "no recording given", "the recording (any format gearbench info reads)"),
    CLI_END_ARGS
};

static json_t *tsa_json(const gb_chain_result *res, const char *tach)
{
    json_t *doc = json_object(), *chans = json_object();
    if (doc == NULL || chans == NULL) {
        json_decref(doc);
        json_decref(chans);
        return NULL;
    }
    gb_json_set(doc, "revolutions", json_integer((json_int_t)res->revolutions));
    gb_json_set(doc, "samples_per_rev", json_integer((json_int_t)res->samples_per_rev));
    gb_json_set(doc, "mean_rpm", json_real(res->mean_rpm));
    gb_json_set(doc, "mesh_order", json_integer((json_int_t)res->mesh_order));
    gb_json_set(doc, "tach", gb_json_text(tach));
    if (angle_json_span(doc, res) != GB_OK) {
        json_decref(chans);
        json_decref(doc);
        return NULL;
    }
    /* the gear condition indicators at the mesh order (docs/indicators.md); a mesh
     * order they do not apply to (below 3: nothing between the mesh harmonics and
     * their sidebands) gives null and says why */
    gb_indicator_options io;
    gb_indicator_options_init(&io, res->mesh_order);
    gb_indicators *ind = gb_indicators_create(res->samples_per_rev, &io);
    if (ind == NULL)
        gb_json_set(doc, "indicators_note", gb_json_text(gb_error_message()));
    for (size_t i = 0; i < res->n_channels; i++) {
        const gb_chain_channel *c = &res->channels[i];
        json_t *o = json_object();
        json_t *t = gb_json_doubles(c->tsa, res->samples_per_rev);
        json_t *a = gb_json_doubles(c->orders, res->samples_per_rev / 2);
        gb_indicator_values v;
        json_t *iv = NULL;
        if (ind != NULL) {
            gb_indicators_reset(ind);
            iv = gb_indicators_execute(ind, c->tsa, &v, NULL) == GB_OK ? indicators_json(&v) : NULL;
        } else {
            iv = json_null();
        }
        if (o == NULL || t == NULL || a == NULL || iv == NULL) {
            json_decref(o);
            json_decref(t);
            json_decref(a);
            json_decref(iv);
            json_decref(chans);
            json_decref(doc);
            gb_indicators_destroy(ind);
            return NULL;
        }
        gb_json_set(o, "tsa", t);
        gb_json_set(o, "orders", a);
        gb_json_set(o, "index", json_real(c->index));
        gb_json_set(o, "indicators", iv);
        gb_json_set(chans, c->name, o);
    }
    gb_indicators_destroy(ind);
    gb_json_set(doc, "channels", chans);
    return doc;
}

static void tsa_text(const gb_chain_result *res, const char *tach)
{
    printf("tach '%s': %zu revolutions of %zu samples, mean %.2f rpm, mesh order %zu\n", tach,
           res->revolutions, res->samples_per_rev, res->mean_rpm, res->mesh_order);
    angle_print_span(res, tach);
    int w = 7;
    for (size_t i = 0; i < res->n_channels; i++)
        if ((int)strlen(res->channels[i].name) > w)
            w = (int)strlen(res->channels[i].name);
    printf("%-*s  %14s  %s\n", w, "channel", "index", "largest orders (order: amplitude)");
    const size_t half = res->samples_per_rev / 2;
    for (size_t i = 0; i < res->n_channels; i++) {
        const gb_chain_channel *c = &res->channels[i];
        printf("%-*s  %14.6g", w, c->name, c->index);
        size_t top[3] = { 0, 0, 0 };
        for (int r = 0; r < 3; r++) {
            for (size_t k = 1; k < half; k++) {
                int used = 0;
                for (int q = 0; q < r; q++)
                    used |= top[q] == k;
                if (!used && (top[r] == 0 || c->orders[k] > c->orders[top[r]]))
                    top[r] = k;
            }
            if (top[r] == 0)
                continue;
            char cell[64];
            snprintf(cell, sizeof cell, "%zu: %.6g", top[r], c->orders[top[r]]);
            printf(r < 2 ? "  %-20s" : "  %s", cell);
        }
        printf("\n");
    }
}

extern const gb_command gb_cmd_tsa;

static int run_tsa(int argc, char **argv)
{
    angle_args a;
    int rc = angle_parse(&gb_cmd_tsa, argc, argv, TSA_OPTIONS | ANGLE_OPT_TACH_REQUIRED, &a);
    if (rc == 0)
        rc = angle_check_output("tsa", &a);
    if (rc != 0) {
        angle_args_free(&a);
        return rc < 0 ? 0 : rc;
    }
    gb_chain_result *res = NULL;
    rc = angle_run_chain("tsa", &a, 0, &res);
    if (rc == 0 && a.output != NULL) {
        gb_recording *out = gb_recording_create();
        int lr = out == NULL ? GB_ENOMEM : angle_set_meta(out, res, a.tach);
        for (size_t i = 0; lr == GB_OK && i < res->n_channels; i++) {
            lr = gb_recording_add(out, res->channels[i].name, res->channels[i].unit, (double)res->samples_per_rev,
                                  res->channels[i].tsa, res->samples_per_rev);
        }
        rc = lr != GB_OK ? cli_fail("tsa", lr, NULL) : angle_write("tsa", &a, out);
        gb_recording_destroy(out);
    }
    if (rc == 0) {
        if (a.json) {
            rc = cli_print_json("tsa", tsa_json(res, a.tach));
        } else {
            tsa_text(res, a.tach);
            rc = cli_finish_stdout("tsa");
        }
    }
    gb_chain_result_destroy(res);
    angle_args_free(&a);
    return rc;
}

const gb_command gb_cmd_tsa = {
    .name = "tsa", .summary = "time synchronous average, order spectrum and mesh-order index",
    .synopsis = "REC --tach CH [options]", .description = description, .options = options,
    .positionals = positionals, .epilog = epilog, .run = run_tsa };
