/* `gearbench indicators`: gear condition indicators (FM0, FM4, NA4, NB4, M6A, M8A,
 * energy ratio, sideband level factor, SER, kurtosis, rms) of each channel's TSA
 * through the chain of `gearbench tsa` (docs/indicators.md fixes the JSON). */
#include "angle_cli.h"
#include "indicators_cli.h"
#include "cli.h"

#include "gearbench/chain.h"
#include "gearbench/indicators.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Gear condition indicators of each channel's TSA over the whole revolutions of the\n"
    "shaft of tach channel CH (the chain of `gearbench tsa`, same options): from the\n"
    "TSA's orders, the regular signal (the mesh harmonics k Z, Z = --mesh-order, the\n"
    "teeth of the gear whose revolutions the TSA spans, at least 3), the residual (the\n"
    "TSA without its mean and the mesh harmonics), the difference (the residual without\n"
    "the first-order sidebands k Z +- 1) and the envelope of the mesh band; then FM0,\n"
    "FM4, M6A, M8A (of the difference), NA4 (of the residual), NB4 (of the envelope),\n"
    "the energy ratio, the sideband level factor, the sideband energy ratio (SER), the\n"
    "kurtosis and rms of the TSA, as MATLAB's gearConditionMetrics and the gear\n"
    "diagnostics literature define them (definitions and references: docs/indicators.md).\n"
    "NA4 and NB4 divide by the mean variance over a run of TSAs: with --blocks K the\n"
    "analysed revolutions are split into K consecutive blocks, each block's TSA is a\n"
    "member of the run in turn, and the values printed are the last block's (the\n"
    "run's end against its history); without it, the one TSA over all revolutions,\n"
    "for which NA4 (NB4) is the normalised kurtosis of its own residual (envelope).\n";

static const char epilog[] =
    "output: --json prints {\"channels\": {\"NAME\": {\"fm0\", \"fm4\", \"na4\", \"nb4\", \"m6a\",\n"
    "\"m8a\", \"energy_ratio\", \"sideband_level_factor\", \"ser\", \"kurtosis\", \"rms\",\n"
    "\"crest_factor\", \"peak_to_peak\", \"rms_residual\", \"rms_difference\", \"run_length\",\n"
    "\"mesh_harmonics\", \"ser_sidebands\", \"nb4_halfwidth\"[, \"blocks\": [one such object per\n"
    "block, in run order]]}}, \"mesh_order\": Z, \"samples_per_rev\": S, \"revolutions\": R,\n"
    "\"blocks\": K, \"tach\": CH, \"first_edge_s\", \"last_edge_s\", \"repairs\"}; an indicator\n"
    "whose denominator signal is empty (e.g. FM4 of a TSA of mesh harmonics only) is\n"
    "null. Without --json, prints a table: channel and the eleven indicators.\n"
    "\n"
    "example:\n"
    "  gearbench indicators bench/1200rpm_4Nm.h5 --tach tach_gear --ppr 215 \\\n"
    "      --mesh-order 30 --samples-per-rev 512 --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option (a mesh order below 3 or with Z + 1 above S/2, more\n"
    "blocks than revolutions), unknown channel, 65 bad data (as tsa), 66 missing or\n"
    "unreadable input\n";

typedef struct ind_args {
    angle_args a;            /* first: the angle table's offsets are relative to it */
    int regular_sidebands;
    long ser_sidebands, nb4_halfwidth, blocks;
} ind_args;

#define IND_OPTIONS (ANGLE_OPT_ALWAYS | ANGLE_OPT_MESH | ANGLE_OPT_MAX_SPEED | ANGLE_OPT_JOBS)
static const cli_option options[] = {
    CLI_INCLUDE(angle_cli_table, IND_OPTIONS),
    CLI_SECTION("the indicators (docs/indicators.md)"),
    CLI_FLAG("regular-sidebands", 0, ind_args, regular_sidebands,
             "the regular signal also holds the first-order sidebands k Z +- 1 (then the "
             "residual is the difference signal)"),
    CLI_INT("ser-sidebands", 0, ind_args, ser_sidebands, 1, 1000, 0, "N",
            "sideband pairs Z +- i, i = 1..N, in the SER (default 6; at most Z - 1)"),
    CLI_INT("nb4-halfwidth", 0, ind_args, nb4_halfwidth, 1, 1 << 23, 0, "H",
            "NB4's band: orders Z - H .. Z + H (default (Z - 1) / 2)"),
    CLI_INT("blocks", 0, ind_args, blocks, 1, 1 << 20, 0, "K",
            "split the analysed revolutions into K blocks: a run of K TSAs for NA4/NB4"),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("REC", angle_args, rec, 0, "no recording given", "the recording (any format gearbench info reads)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_indicators;

/* One channel's indicators: the whole TSA, or the run of block TSAs (the last block's
 * values in *last, each block's in blocks[K]) */
static int channel_indicators(const ind_args *ia, const gb_chain_result *res, const gb_chain_channel *c,
                              gb_indicators *ind, gb_indicator_values *last, gb_indicator_values *blocks,
                              double *tsa)
{
    gb_indicators_reset(ind);
    const size_t K = (size_t)ia->blocks, R = res->revolutions, S = res->samples_per_rev;
    if (K <= 1)
        return gb_indicators_execute(ind, c->tsa, last, NULL);
    for (size_t b = 0; b < K; b++) {
        const size_t r0 = b * R / K, r1 = (b + 1) * R / K;
        int rc = gb_tsa_compute(c->angle + r0 * S, r1 - r0, S, tsa);
        if (rc == GB_OK)
            rc = gb_indicators_execute(ind, tsa, &blocks[b], NULL);
        if (rc != GB_OK)
            return gb_error_prefix("channel '%s', block %zu: ", c->name, b + 1);
    }
    *last = blocks[K - 1];
    return GB_OK;
}

static void print_text(const gb_chain_result *res, const char *tach, const gb_indicator_values *v, size_t K)
{
    printf("tach '%s': %zu revolutions of %zu samples, mean %.2f rpm, mesh order %zu%s\n", tach,
           res->revolutions, res->samples_per_rev, res->mean_rpm, res->mesh_order,
           K > 1 ? "" : " (one TSA: NA4, NB4 against its own variance)");
    if (K > 1)
        printf("a run of %zu block TSAs: the last block's values, NA4 and NB4 against the run\n", K);
    angle_print_span(res, tach);
    int w = 7;
    for (size_t i = 0; i < res->n_channels; i++)
        if ((int)strlen(res->channels[i].name) > w)
            w = (int)strlen(res->channels[i].name);
    printf("%-*s %9s %9s %9s %9s %9s %9s %9s %9s %9s %9s %11s\n", w, "channel", "fm0", "fm4", "na4", "nb4",
           "m6a", "m8a", "er", "slf", "ser", "kurtosis", "rms");
    for (size_t i = 0; i < res->n_channels; i++) {
        const gb_indicator_values *x = &v[i];
        printf("%-*s %9.4g %9.4g %9.4g %9.4g %9.4g %9.4g %9.4g %9.4g %9.4g %9.4g %11.5g\n", w,
               res->channels[i].name, x->fm0, x->fm4, x->na4, x->nb4, x->m6a, x->m8a, x->energy_ratio,
               x->sideband_level_factor, x->ser, x->kurtosis, x->rms);
    }
}

static json_t *to_json(const gb_chain_result *res, const char *tach, const gb_indicator_values *v,
                       const gb_indicator_values *blocks, size_t K)
{
    json_t *doc = json_object(), *chans = json_object();
    int ok = doc != NULL && chans != NULL && angle_json_span(doc, res) == GB_OK;
    for (size_t i = 0; ok && i < res->n_channels; i++) {
        json_t *o = indicators_json(&v[i]);
        ok = o != NULL;
        if (ok && K > 1) {
            json_t *arr = json_array();
            ok = arr != NULL && gb_json_set(o, "blocks", arr) == 0;
            for (size_t b = 0; ok && b < K; b++)
                ok = json_array_append_new(arr, indicators_json(&blocks[i * K + b])) == 0;
        }
        ok = ok && gb_json_set(chans, res->channels[i].name, o) == 0;
    }
    if (!ok) {
        json_decref(chans);
        json_decref(doc);
        return NULL;
    }
    gb_json_set(doc, "channels", chans);
    gb_json_set(doc, "mesh_order", json_integer((json_int_t)res->mesh_order));
    gb_json_set(doc, "samples_per_rev", json_integer((json_int_t)res->samples_per_rev));
    gb_json_set(doc, "mean_rpm", json_real(res->mean_rpm));
    gb_json_set(doc, "blocks", json_integer((json_int_t)K));
    gb_json_set(doc, "tach", gb_json_text(tach));
    return doc;
}

static int run_indicators(int argc, char **argv)
{
    ind_args ia = { .blocks = 1 };
    int rc = angle_parse(&gb_cmd_indicators, argc, argv, IND_OPTIONS | ANGLE_OPT_TACH_REQUIRED, &ia.a);
    angle_args *a = &ia.a;
    if (rc != 0) {
        angle_args_free(a);
        return rc < 0 ? 0 : rc;
    }
    /* the options checked before the chain runs */
    gb_indicator_options io;
    gb_indicator_options_init(&io, (size_t)a->mesh_order);
    io.regular_sidebands = ia.regular_sidebands;
    if (ia.ser_sidebands > 0)
        io.ser_sidebands = (size_t)ia.ser_sidebands;
    io.nb4_halfwidth = (size_t)ia.nb4_halfwidth;
    gb_indicators *ind = gb_indicators_create((size_t)a->samples_per_rev, &io);
    if (ind == NULL) {
        rc = cli_usage("indicators", "%s", gb_error_message() + strlen("indicators: "));
        angle_args_free(a);
        return rc;
    }
    const size_t K = (size_t)ia.blocks;
    gb_chain_result *res = NULL;
    rc = angle_run_chain("indicators", a, K > 1, &res);
    if (rc == 0 && K > res->revolutions)
        rc = cli_usage("indicators", "--blocks %zu is more than the %zu revolutions analysed", K,
                       res->revolutions);
    gb_indicator_values *v = NULL, *blocks = NULL;
    double *tsa = NULL;
    if (rc == 0) {
        v = calloc(res->n_channels > 0 ? res->n_channels : 1, sizeof *v);
        blocks = calloc(res->n_channels * K > 0 ? res->n_channels * K : 1, sizeof *blocks);
        tsa = malloc(res->samples_per_rev * sizeof *tsa);
        if (v == NULL || blocks == NULL || tsa == NULL)
            rc = cli_fail("indicators", GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; rc == 0 && i < res->n_channels; i++)
        if (channel_indicators(&ia, res, &res->channels[i], ind, &v[i], blocks + i * K, tsa) != GB_OK)
            rc = cli_fail("indicators", gb_error_code(), NULL);
    if (rc == 0) {
        if (a->json) {
            rc = cli_print_json("indicators", to_json(res, a->tach, v, blocks, K));
        } else {
            print_text(res, a->tach, v, K);
            rc = cli_finish_stdout("indicators");
        }
    }
    free(v);
    free(blocks);
    free(tsa);
    gb_indicators_destroy(ind);
    gb_chain_result_destroy(res);
    angle_args_free(a);
    return rc;
}

const gb_command gb_cmd_indicators = {
    .name = "indicators", .summary = "gear condition indicators (FM0, FM4, NA4, NB4, SER, ...) of TSAs",
    .synopsis = "REC --tach CH --mesh-order Z [--samples-per-rev S] [--blocks K] [options] [--json]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run_indicators };
