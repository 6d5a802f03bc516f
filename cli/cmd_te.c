/* `gearbench te`: the transmission error from the worm and gear tachs (paper Eq. 22,
 * docs/tach.md), on the worm's angle grid, its TSA over worm revolutions, order spectrum and
 * mesh-order index, with the tape geometry handled as docs/tach.md requires. */
#include "cli.h"
#include "tach_cli.h"
#include "model_options.h"

#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/model.h"
#include "gearbench/output.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char sign_text[] =
    "positive when the worm leads the gear: the model's mesh compression delta (docs/model.md)";

static const char description[] =
    "Transmission error from two encoders (paper Eq. 22): both shaft angles, positive in\n"
    "their direction of rotation, from splines through the edge times of the two tachs,\n"
    "sampled on S uniform worm angles per revolution starting on stripe 0 of the worm tape;\n"
    "te = cos(phi_n) cos(lambda) R_g (theta_w Z_w/Z_g - theta_g) (Eq. 22 without its\n"
    "kinematic part), minus a least-squares line; then its TSA over the whole worm\n"
    "revolutions, the order spectrum and the index at the mesh order Z_w. Sign: positive\n"
    "when the worm leads the gear, the model's mesh compression delta in all four\n"
    "hand/rotation cases. Unit: m along the line of action.\n"
    "\n"
    "Tapes (docs/tach.md): a tape corrected over its own shaft's revolutions loses\n"
    "everything synchronous with that shaft, and the mesh-order TE is synchronous with\n"
    "both (worm order Z_w, gear order Z_g). So the worm tape is left uncorrected unless a\n"
    "calibration recording (coast-down or unloaded run) gives its geometry; the same holds\n"
    "for the gear tape, whose --gear-tape-correction is offered for gear orders other\n"
    "than the mesh orders only. An uncorrected tape whose own stripe errors, estimated\n"
    "from REC, are a noticeable part of the TE is named in a warning with their size.\n"
    "\n"
    "Checks: the measured speed ratio worm/gear must be within 1 % of Z_g/Z_w (exit 65\n"
    "otherwise; 'the tachs look swapped' when it is the inverse).\n";

static const char epilog[] =
    "the two tachs: each option of the tach group (docs/tach.md) with the prefix worm-\n"
    "or gear- applies to that tach; without a prefix, --threshold, --hysteresis,\n"
    "--rising/--falling, --tolerance, --repair-pulses and --ppr-override apply to both\n"
    "(a prefixed one wins). --worm-tape-correction and --gear-tape-correction estimate\n"
    "each tape from REC itself (which removes the mesh-order TE: see above). --from/--to\n"
    "keep only the worm revolutions within [S, S'] s (the pulse check and tapes use the\n"
    "whole record); --names applies to CALREC too.\n"
    "\n"
    "output: --json prints {\"revolutions\": R, \"samples_per_rev\": S, \"mean_rpm\": r,\n"
    "\"sign_convention\": \"...\", \"worm_tape\": \"uncorrected\"|\"calibrated\"|\"corrected\",\n"
    "\"te_tsa\": [S values, m], \"orders\": [S/2 values, m], \"index\": A, \"gear_tape\":\n"
    "\"uncorrected\"|\"corrected\"|\"calibrated\", \"mesh_order\": Z_w, \"unit\": \"m\",\n"
    "\"lead_angle_deg\": L, \"gear_mean_rpm\": r, \"worm_tach\", \"gear_tach\",\n"
    "\"missing_pulses\": m, \"extra_pulses\": e, \"first_edge_s\", \"last_edge_s\" (the worm\n"
    "revolutions used), \"repairs\": [{\"time_s\", \"kind\", \"tach\"}], \"speed_ratio\":\n"
    "worm/gear measured, \"warnings\": [\"...\"]}. -o FILE writes the TE TSA as a recording\n"
    "(.csv: CSV, else HDF5): channel te_tsa (m), S samples whose 'sample_rate' is S per\n"
    "REVOLUTION of the worm; meta: domain = \"angle\", samples_per_rev, revolutions,\n"
    "mean_rpm, reference_tach, theta_start_rad, sign_convention, worm_tape, gear_tape.\n"
    "\n"
    "example:\n"
    "  gearbench te bench/1200rpm_8Nm.h5 --worm-tach tach_worm --worm-ppr 25 \\\n"
    "      --gear-tach tach_gear --gear-ppr 215 --worm-tape-calibration bench/coastdown.h5 --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, unknown channel or a ppr that contradicts the\n"
    "channel's attribute, 65 bad data (NaN, no pulses, missing/extra pulses refused, too\n"
    "short, a speed ratio off Z_g/Z_w), 66 missing or unreadable input, 73 cannot create\n"
    "the output, 74 I/O error, 78 bad parameter file or --set\n";

typedef struct te_args {
    const char *rec, *wt, *gt, *params, *cal, *gcal, *output;
    const char **sets;
    size_t n_sets;
    long spr, zw, zg;
    double pa_deg, la_deg, rw_mm, rg_mm;
    int linear, json;
    tach_cli common, worm, gear;
    read_cli r;
    cli_model_options mo;   /* --params, --set */
    cli_geometry geo;
    cli_output out;         /* -o, --json: copied to output, json */
} te_args;

static const cli_option options[] = {
    CLI_INT("samples-per-rev", 0, te_args, spr, 4, 1 << 20, CLI_EVEN, "S",
            "worm angle samples per revolution (default 1024)"),
    CLI_PATH("worm-tape-calibration", 0, te_args, cal, "CALREC",
             "worm tape geometry estimated from channel --worm-tach of the calibration recording CALREC",
             .aliases = "tape-calibration"),
    CLI_PATH("gear-tape-calibration", 0, te_args, gcal, "CALREC",
             "gear tape geometry from CALREC's --gear-tach"),
    CLI_FLAG("linear", 0, te_args, linear, "linear edge crossing (biased; for comparison)"),
    CLI_GROUP(te_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_GROUP_TITLED("gearbox (default: the shipped worm-gear.ini, the paper's gearbox)",
                     te_args, mo, cli_model_table, "", CLI_MODEL_FILE_ONLY),
    CLI_GROUP_TITLED("gearbox (default: the shipped worm-gear.ini, the paper's gearbox)",
                     te_args, geo, cli_geometry_table, "", 0),
    CLI_GROUP_TITLED("the worm tach (docs/tach.md)", te_args, worm, tach_cli_table, "worm-", 0),
    CLI_GROUP_TITLED("the gear tach", te_args, gear, tach_cli_table, "gear-", 0),
    CLI_GROUP_TITLED("both tachs (a prefixed option wins)", te_args, common, tach_cli_table, "",
                     TACH_CLI_SHARED),
    CLI_GROUP(te_args, r, read_cli_table, "", 0),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("REC", te_args, rec, 0, "no recording given", "the recording holding both tachs"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_te;

static void tach_opts(const te_args *a, const tach_cli *t, int ppr, gb_tach_options *o)
{
    tach_cli_to_tach_options(t, ppr, o);
    o->edges.method = a->linear ? GB_EDGE_LINEAR : GB_EDGE_SINC;
}

/* stripe angles of channel `name` in calibration recording `path`, estimated over its
 * revolutions; 0 or the exit code (printed) */
static int calibrate(const te_args *a, const tach_cli *tc, const char *path, const char *name,
                     long ppr_opt, double **stripes, int *ppr_out)
{
    int ec = 0;
    const char *load[1] = { name };
    gb_recording *rec = cli_read_recording("te", path, a->r.names, load, 1, &ec);
    if (rec == NULL)
        return ec;
    gb_channel ch;
    if (gb_recording_get(rec, name, &ch) != GB_OK) {
        ec = cli_fail("te", gb_error_code(), NULL);
        gb_recording_destroy(rec);
        return ec;
    }
    int ppr = ppr_opt > 0 ? (int)ppr_opt : ch.ppr;
    if (ppr <= 0) {
        gb_recording_destroy(rec);
        return cli_usage("te", "calibration channel '%s' in '%s' has no ppr attribute: give its ppr",
                         name, path);
    }
    gb_tach_options o;
    tach_opts(a, tc, ppr, &o);
    o.tape_correction = 1;
    gb_tach *t = gb_tach_from_pulses(ch.data, ch.length, ch.sample_rate, &o);
    if (t == NULL) {
        gb_error_prefix("calibration '%s', channel '%s': ", path, name);
        ec = cli_fail("te", gb_error_code(), NULL);
        gb_recording_destroy(rec);
        return ec;
    }
    *stripes = malloc((size_t)ppr * sizeof **stripes);
    if (*stripes == NULL) {
        ec = cli_fail("te", GB_ENOMEM, "out of memory");
    } else {
        memcpy(*stripes, gb_tach_stripe_angles(t), (size_t)ppr * sizeof **stripes);
        *ppr_out = ppr;
    }
    gb_tach_destroy(t);
    gb_recording_destroy(rec);
    return ec;
}

static int geometry(const te_args *a, gb_te_geometry *g)
{
    gb_params p;
    gb_params_init(&p);
    char path[GB_PATH_MAX];
    if (a->params != NULL) {
        if (gb_params_load(&p, a->params) != GB_OK)
            return cli_fail("te", gb_error_code(), NULL);
    } else if (gb_params_default_path(path, sizeof path) == GB_OK) {
        if (gb_params_load(&p, path) != GB_OK)
            return cli_fail("te", gb_error_code(), NULL);
    }
    /* else: the built-in values, which are the paper's gearbox too */
    for (size_t i = 0; i < a->n_sets; i++)
        if (gb_params_set(&p, a->sets[i]) != GB_OK)
            return cli_fail("te", gb_error_code(), "--set: %s%s", gb_error_message(),
                            cli_param_hint(a->sets[i]));
    g->pressure_angle_rad = isnan(a->pa_deg) ? p.pressure_angle_rad : a->pa_deg * M_PI / 180.0;
    /* like the model: lambda from the radii (a file's lead_angle_deg is only checked
     * there), unless given here */
    g->lead_angle_rad = isnan(a->la_deg) ? NAN : a->la_deg * M_PI / 180.0;
    g->worm_radius_m = isnan(a->rw_mm) ? p.worm_radius_m : a->rw_mm * 1e-3;
    g->gear_radius_m = isnan(a->rg_mm) ? p.gear_radius_m : a->rg_mm * 1e-3;
    g->worm_starts = a->zw > 0 ? (int)a->zw : p.worm_starts;
    g->gear_teeth = a->zg > 0 ? (int)a->zg : p.gear_teeth;
    return 0;
}

static int parse(int argc, char **argv, te_args *a)
{
    const char *cmd = "te";
    memset(a, 0, sizeof *a);
    a->spr = 1024;
    a->pa_deg = a->la_deg = a->rw_mm = a->rg_mm = NAN;
    tach_cli_init(&a->common, "");
    tach_cli_init(&a->worm, "worm-");
    tach_cli_init(&a->gear, "gear-");
    read_cli_init(&a->r);
    cli_model_options_init(&a->mo);
    cli_geometry_init(&a->geo);
    int ec = cli_parse(&gb_cmd_te, argc, argv, a);
    a->sets = a->mo.sets.v;
    a->n_sets = a->mo.sets.n;
    if (ec != 0)
        return ec;
    a->params = a->mo.params;
    a->output = a->out.path;
    a->json = a->out.json;
    a->pa_deg = a->geo.pressure_angle_deg;
    a->la_deg = a->geo.lead_angle_deg;
    a->rw_mm = a->geo.worm_radius_mm;
    a->rg_mm = a->geo.gear_radius_mm;
    a->zw = a->geo.worm_starts;
    a->zg = a->geo.gear_teeth;
    tach_cli_inherit(&a->worm, &a->common);
    tach_cli_inherit(&a->gear, &a->common);
    a->wt = a->worm.channel;
    a->gt = a->gear.channel;
    if (a->wt == NULL || a->gt == NULL)
        return cli_usage(cmd, "--worm-tach CH and --gear-tach CH are required (or --worm-edges/"
                              "--worm-angle, --gear-edges/--gear-angle)");
    if (strcmp(a->wt, a->gt) == 0)
        return cli_usage(cmd, "the worm and gear tachs are the same channel '%s'", a->wt);
    if ((ec = tach_cli_check(cmd, &a->common)) != 0 || (ec = tach_cli_check(cmd, &a->worm)) != 0 ||
        (ec = tach_cli_check(cmd, &a->gear)) != 0 || (ec = read_cli_check(cmd, &a->r)) != 0)
        return ec;
    if (a->gear.tape_correction && a->gcal != NULL)
        return cli_usage(cmd, "--gear-tape-correction and --gear-tape-calibration exclude each other");
    if (a->worm.tape_correction && a->cal != NULL)
        return cli_usage(cmd, "--worm-tape-correction and --worm-tape-calibration exclude each other");
    if ((a->cal != NULL && a->worm.source != GB_TACH_PULSES) ||
        (a->gcal != NULL && a->gear.source != GB_TACH_PULSES))
        return cli_usage(cmd, "a tape calibration needs a pulse-train tach (--worm-tach / --gear-tach)");
    if (a->output != NULL) {
        char *in = realpath(a->rec, NULL), *out = realpath(a->output, NULL);
        int same = in != NULL && out != NULL && strcmp(in, out) == 0;
        free(in);
        free(out);
        if (same)
            return cli_usage(cmd, "-o '%s' is the input recording; refusing to overwrite it", a->output);
    }
    return 0;
}

static json_t *te_json(const te_args *a, const gb_te_result *r, const gb_tach *worm,
                       const gb_tach *gear)
{
    json_t *doc = json_object();
    json_t *jt = gb_json_doubles(r->tsa, r->samples_per_rev),
           *jo = gb_json_doubles(r->orders, r->samples_per_rev / 2);
    if (doc == NULL || jt == NULL || jo == NULL) {
        json_decref(doc);
        json_decref(jt);
        json_decref(jo);
        return NULL;
    }
    gb_json_set(doc, "revolutions", json_integer((json_int_t)r->revolutions));
    gb_json_set(doc, "samples_per_rev", json_integer((json_int_t)r->samples_per_rev));
    gb_json_set(doc, "mean_rpm", json_real(r->mean_rpm));
    gb_json_set(doc, "sign_convention", gb_json_text(sign_text));
    gb_json_set(doc, "worm_tape", gb_json_text(gb_te_tape_name(r->worm_tape)));
    gb_json_set(doc, "te_tsa", jt);
    gb_json_set(doc, "orders", jo);
    gb_json_set(doc, "index", json_real(r->index));
    gb_json_set(doc, "gear_tape", gb_json_text(gb_te_tape_name(r->gear_tape)));
    gb_json_set(doc, "mesh_order", json_integer((json_int_t)r->mesh_order));
    gb_json_set(doc, "unit", gb_json_text("m"));
    gb_json_set(doc, "lead_angle_deg", json_real(r->lead_angle_rad * 180.0 / M_PI));
    gb_json_set(doc, "gear_mean_rpm", json_real(r->gear_mean_rpm));
    gb_json_set(doc, "worm_tach", gb_json_text(a->wt));
    gb_json_set(doc, "gear_tach", gb_json_text(a->gt));
    gb_json_set(doc, "missing_pulses", json_integer((json_int_t)r->missing));
    gb_json_set(doc, "extra_pulses", json_integer((json_int_t)r->extra));
    gb_json_set(doc, "first_edge_s", json_real(r->first_edge_s));
    gb_json_set(doc, "last_edge_s", json_real(r->last_edge_s));
    gb_json_set(doc, "speed_ratio", json_real(r->speed_ratio));
    json_t *reps = json_array(), *warn = json_array();
    for (int w = 0; w < 2; w++) {
        const gb_pulse_report *pr = gb_tach_report(w ? gear : worm);
        for (size_t i = 0; pr != NULL && reps != NULL && i < pr->n_repairs; i++) {
            json_t *o = json_object();
            gb_json_set(o, "time_s", json_real(pr->repairs[i].time_s));
            gb_json_set(o, "kind", gb_json_text(pr->repairs[i].kind == GB_PULSE_INSERTED ? "inserted"
                                                                                                  : "removed"));
            gb_json_set(o, "tach", gb_json_text(w ? a->gt : a->wt));
            json_array_append_new(reps, o);
        }
    }
    for (int i = 0; warn != NULL && i < r->n_warnings; i++)
        json_array_append_new(warn, gb_json_text(r->warnings[i]));
    if (reps == NULL || warn == NULL) {
        json_decref(reps);
        json_decref(warn);
        json_decref(doc);
        return NULL;
    }
    gb_json_set(doc, "repairs", reps);
    gb_json_set(doc, "warnings", warn);
    return doc;
}

static int write_output(const te_args *a, const gb_te_result *r)
{
    gb_recording *out = gb_recording_create();
    int rc = out == NULL ? gb_error_set(GB_ENOMEM, "out of memory")
                         : gb_recording_add(out, "te_tsa", "m", (double)r->samples_per_rev, r->tsa,
                                                          r->samples_per_rev);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "domain", "angle");
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "samples_per_rev", (double)r->samples_per_rev);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "revolutions", (double)r->revolutions);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "mean_rpm", r->mean_rpm);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "reference_tach", a->wt);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "theta_start_rad", r->theta_start);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "sign_convention", sign_text);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "worm_tape", gb_te_tape_name(r->worm_tape));
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "gear_tape", gb_te_tape_name(r->gear_tape));
    if (rc == GB_OK) {
        gb_write_options wo = { .format = cli_output_format(a->output), .float32 = 0,
                                .deflate_level = -1 };
        rc = gb_recording_write(out, a->output, &wo);
    }
    gb_recording_destroy(out);
    return rc;
}

/* the text output: the run, the tachs' spans and repairs, the ratio, the warnings, the
 * TSA's peak to peak and index, the first ten orders */
static void print_text(const te_args *a, const gb_te_result *rp, const gb_tach *worm, const gb_tach *gear,
                       int wppr, int gppr, const gb_te_geometry *gm)
{
    const size_t S = rp->samples_per_rev;
    printf("te from '%s' (worm, %d ppr) and '%s' (gear, %d ppr): %zu worm revolutions of %zu "
           "samples, mean %.2f rpm\n", a->wt, wppr, a->gt, gppr, rp->revolutions, S, rp->mean_rpm);
    printf("worm tape %s, gear tape %s; sign: %s\n", gb_te_tape_name(rp->worm_tape),
           gb_te_tape_name(rp->gear_tape), sign_text);
    char label[300];
    snprintf(label, sizeof label, "worm tach '%s'", a->wt);
    tach_cli_print_span(label, rp->revolutions, rp->first_edge_s, rp->last_edge_s, gb_tach_report(worm),
                        0.0);
    snprintf(label, sizeof label, "gear tach '%s'", a->gt);
    const gb_pulse_report *gr = gb_tach_report(gear);
    if (gr != NULL && (gr->n_repairs > 0 || gr->missing > 0 || gr->extra > 0))
        tach_cli_print_span(label, rp->revolutions, rp->first_edge_s, rp->last_edge_s, gr, 0.0);
    printf("speed ratio worm/gear %.6g (Z_g/Z_w = %d/%d)\n", rp->speed_ratio, gm->gear_teeth,
           gm->worm_starts);
    for (int i = 0; i < rp->n_warnings; i++)
        printf("warning: %s\n", rp->warnings[i]);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t j = 0; j < S; j++) {
        lo = fmin(lo, rp->tsa[j]);
        hi = fmax(hi, rp->tsa[j]);
    }
    printf("TE TSA peak-to-peak %.6g m; index (order %zu) %.6g m\n", hi - lo, rp->mesh_order,
           rp->index);
    printf("order amplitude_m\n");
    for (size_t k = 1; k <= 10 && k < S / 2; k++)
        printf("%zu %.6g\n", k, rp->orders[k]);
}

/* the TE pipeline's options from the command line */
static void te_options(const te_args *a, const gb_te_geometry *g, int worm_calibrated,
                       int gear_calibrated, gb_te_options *to)
{
    gb_te_options_init(to);
    to->geom = *g;
    to->samples_per_rev = (size_t)a->spr;
    to->from_s = a->r.from_s;
    to->to_s = a->r.to_s;
    to->worm_name = a->wt;
    to->gear_name = a->gt;
    to->worm_tape = worm_calibrated ? GB_TE_TAPE_CALIBRATED
                    : a->worm.tape_correction ? GB_TE_TAPE_CORRECTED : GB_TE_TAPE_UNCORRECTED;
    to->gear_tape = gear_calibrated ? GB_TE_TAPE_CALIBRATED
                    : a->gear.tape_correction ? GB_TE_TAPE_CORRECTED : GB_TE_TAPE_UNCORRECTED;
    to->worm_tape_check = a->worm.source == GB_TACH_PULSES;
    to->gear_tape_check = a->gear.source == GB_TACH_PULSES;
    to->drop_signal = a->output == NULL;   /* only -o writes the TE signal itself */
}

static int run_te(int argc, char **argv)
{
    const char *cmd = "te";
    te_args a;
    int ec = parse(argc, argv, &a);
    if (ec != 0) {
        free(a.sets);
        return ec < 0 ? 0 : ec;
    }
    gb_te_geometry g;
    gb_recording *rec = NULL;
    gb_recording_file *file = NULL;
    gb_tach *worm = NULL, *gear = NULL;
    gb_te_result *res = NULL;
    double *wcal = NULL, *gcal = NULL;
    if ((ec = geometry(&a, &g)) != 0)
        goto done;
    if (g.worm_starts >= (int)(a.spr / 2)) {
        ec = cli_usage(cmd, "the mesh order %d needs more than %ld samples per revolution",
                       g.worm_starts, a.spr);
        goto done;
    }
    const char *load[2] = { a.wt, a.gt };
    /* pulse trains are read a window at a time (their edges kept); else whole */
    const int streamed = a.worm.source == GB_TACH_PULSES && a.gear.source == GB_TACH_PULSES;
    size_t iw = 0, ig = 0;
    gb_channel cw, cg;
    if (streamed) {
        gb_read_options ro;
        read_cli_to_options(&a.r, &ro);
        ro.channels = load;
        ro.n_channels = 2;
        if ((file = gb_recording_file_open(a.rec, &ro)) == NULL) {
            ec = cli_fail(cmd, gb_error_code(), NULL);
            goto done;
        }
        for (size_t i = 0; i < gb_recording_file_count(file); i++) {
            gb_channel c;
            gb_recording_file_channel(file, i, &c);
            if (strcmp(c.name, a.wt) == 0)
                iw = i;
            if (strcmp(c.name, a.gt) == 0)
                ig = i;
        }
        gb_recording_file_channel(file, iw, &cw);
        gb_recording_file_channel(file, ig, &cg);
    } else {
        if ((rec = read_cli_read(cmd, &a.r, a.rec, load, 2, &ec)) == NULL)
            goto done;
        if (gb_recording_get(rec, a.wt, &cw) != GB_OK || gb_recording_get(rec, a.gt, &cg) != GB_OK) {
            ec = cli_fail(cmd, gb_error_code(), NULL);
            goto done;
        }
    }
    int wppr = 0, gppr = 0;
    if ((ec = tach_cli_resolve_ppr(cmd, &a.worm, a.worm.source == GB_TACH_ANGLE ? 0 : cw.ppr,
                                   a.worm.source == GB_TACH_ANGLE ? 64 : 0, &wppr)) != 0 ||
        (ec = tach_cli_resolve_ppr(cmd, &a.gear, a.gear.source == GB_TACH_ANGLE ? 0 : cg.ppr,
                                   a.gear.source == GB_TACH_ANGLE ? 64 : 0, &gppr)) != 0)
        goto done;
    int cppr = 0;
    if (a.cal != NULL && (ec = calibrate(&a, &a.worm, a.cal, a.wt, wppr, &wcal, &cppr)) != 0)
        goto done;
    if (a.gcal != NULL && (ec = calibrate(&a, &a.gear, a.gcal, a.gt, gppr, &gcal, &cppr)) != 0)
        goto done;
    gb_tach_options wo, go;
    tach_opts(&a, &a.worm, wppr, &wo);
    tach_opts(&a, &a.gear, gppr, &go);
    wo.tape_angles = wcal;
    go.tape_angles = gcal;
    double off = 0.0;
    if (streamed && (worm = gb_tach_from_file_pulses(file, iw, 0, cw.length, &wo)) == NULL)
        gb_error_prefix("channel '%s': ", cw.name);
    if ((streamed ? worm : (worm = tach_cli_build(&a.worm, &cw, wppr, &wo, 0.0, INFINITY, &off))) == NULL) {
        gb_error_prefix("worm tach: ");
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (streamed && (gear = gb_tach_from_file_pulses(file, ig, 0, cg.length, &go)) == NULL)
        gb_error_prefix("channel '%s': ", cg.name);
    if ((streamed ? gear : (gear = tach_cli_build(&a.gear, &cg, gppr, &go, 0.0, INFINITY, &off))) == NULL) {
        gb_error_prefix("gear tach: ");
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    /* the TE pipeline (docs/tach.md "The TE pipeline") */
    gb_te_options to;
    te_options(&a, &g, wcal != NULL, gcal != NULL, &to);
    if ((res = gb_te_run(worm, gear, &to)) == NULL) {
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    const gb_te_result *rp = res;
    if (a.output != NULL && write_output(&a, rp) != GB_OK) {
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    for (int i = 0; i < rp->n_warnings; i++)
        fprintf(stderr, "gearbench te: warning: %s\n", rp->warnings[i]);
    if (a.json) {
        ec = cli_print_json(cmd, te_json(&a, rp, worm, gear));
    } else {
        print_text(&a, rp, worm, gear, wppr, gppr, &g);
        ec = cli_finish_stdout(cmd);
    }
done:
    gb_te_result_destroy(res);
    gb_tach_destroy(worm);
    gb_tach_destroy(gear);
    gb_recording_destroy(rec);
    gb_recording_file_close(file);
    free(wcal);
    free(gcal);
    free(a.sets);
    read_cli_free(&a.r);
    return ec;
}

const gb_command gb_cmd_te = {
    .name = "te", .summary = "transmission error from the worm and gear tachs (Eq. 22)",
    .synopsis = "REC --worm-tach CH [--worm-ppr N] --gear-tach CH [--gear-ppr N] [options]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run_te };
