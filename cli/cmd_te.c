/* `gearbench te`: the transmission error from the worm and gear tachs (paper Eq. 22, SPEC
 * 3.8), on the worm's angle grid, its TSA over worm revolutions, order spectrum and
 * mesh-order index, with the tape geometry handled as SPEC 3.2 requires. */
#include "cli.h"

#include "gearbench/dsp.h"
#include "gearbench/model.h"
#include "gearbench/output.h"
#include "gearbench/tach.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char sign_text[] =
    "positive when the worm leads the gear: the model's mesh compression delta (SPEC 4)";

static const char usage_text[] =
    "usage: gearbench te REC --worm-tach CH [--worm-ppr N] --gear-tach CH [--gear-ppr N]\n"
    "                    [--params FILE] [--set SECTION.KEY=VAL]... [--pressure-angle-deg A]\n"
    "                    [--lead-angle-deg L] [--worm-radius-mm R] [--gear-radius-mm R]\n"
    "                    [--worm-starts Z] [--gear-teeth Z] [--samples-per-rev S]\n"
    "                    [--tape-calibration CALREC] [--gear-tape-calibration CALREC]\n"
    "                    [--gear-tape-correction] [--falling] [--linear] [--repair]\n"
    "                    [--names a,b,c] [--json] [-o OUT.h5|OUT.csv]\n"
    "\n"
    "Transmission error from two encoders (paper Eq. 22): both shaft angles, positive in\n"
    "their direction of rotation, from splines through the edge times of the two tachs,\n"
    "sampled on S uniform worm angles per revolution starting on stripe 0 of the worm tape;\n"
    "te = cos(phi_n) cos(lambda) R_g (theta_w Z_w/Z_g - theta_g) (Eq. 22 without its\n"
    "kinematic part), minus a least-squares line; then its TSA over the whole worm\n"
    "revolutions, the order spectrum and the index at the mesh order Z_w. Sign: positive\n"
    "when the worm leads the gear, the model's mesh compression delta in all four\n"
    "hand/rotation cases. Unit: m along the line of action.\n"
    "\n"
    "Tapes (SPEC 3.2): a tape corrected over its own shaft's revolutions loses everything\n"
    "synchronous with that shaft, and the mesh-order TE is synchronous with both (worm\n"
    "order Z_w, gear order Z_g). So the worm tape is left uncorrected unless a calibration\n"
    "recording (coast-down or unloaded run) gives its geometry; the same holds for the\n"
    "gear tape, whose --gear-tape-correction is offered for gear orders other than the\n"
    "mesh orders only.\n"
    "\n"
    "options:\n"
    "  --worm-tach CH, --gear-tach CH   the two tach channels (required)\n"
    "  --worm-ppr N, --gear-ppr N       edges per revolution (default: each channel's\n"
    "                         ppr attribute)\n"
    "  --params FILE          gearbox geometry from a parameter file ([gearbox] keys);\n"
    "                         default: the shipped datasets/worm-gear.ini (the paper's\n"
    "                         gearbox) when it is found\n"
    "  --set SECTION.KEY=VAL  override a parameter, e.g. --set gearbox.gear_teeth=31\n"
    "  --pressure-angle-deg A, --lead-angle-deg L, --worm-radius-mm R, --gear-radius-mm R,\n"
    "  --worm-starts Z, --gear-teeth Z   override single geometry values; the lead angle\n"
    "                         is derived from the radii, tan = Z_w R_g / (Z_g R_w), as the\n"
    "                         model does (a file's lead_angle_deg is not used), unless\n"
    "                         --lead-angle-deg is given\n"
    "  --samples-per-rev S    worm angle samples per revolution, even, >= 4 (default 1024)\n"
    "  --tape-calibration CALREC   worm tape geometry estimated from channel --worm-tach\n"
    "                         of the calibration recording CALREC\n"
    "  --gear-tape-calibration CALREC   gear tape geometry from CALREC's --gear-tach\n"
    "  --gear-tape-correction estimate the gear tape's geometry over the gear revolutions\n"
    "                         of REC itself (removes the mesh-order TE: see above)\n"
    "  --falling              use falling edges (default rising)\n"
    "  --linear               linear edge crossing (biased; for comparison)\n"
    "  --repair               repair missing / extra pulses (default: refuse)\n"
    "  --names a,b,c          channel names of an audio-file recording (also CALREC)\n"
    "  --json                 print {\"revolutions\": R, \"samples_per_rev\": S, \"mean_rpm\": r,\n"
    "                         \"sign_convention\": \"...\", \"worm_tape\": \"uncorrected\"|\n"
    "                         \"calibrated\", \"te_tsa\": [S values, m], \"orders\": [S/2\n"
    "                         values, m], \"index\": A, \"gear_tape\": \"uncorrected\"|\n"
    "                         \"corrected\"|\"calibrated\", \"mesh_order\": Z_w, \"unit\": \"m\",\n"
    "                         \"lead_angle_deg\": L, \"gear_mean_rpm\": r,\n"
    "                         \"missing_pulses\": m, \"extra_pulses\": e}\n"
    "  -o, --output FILE      write the TE TSA as a recording (.csv: CSV, else HDF5):\n"
    "                         channel te_tsa (m), S samples whose 'sample_rate' is S per\n"
    "                         REVOLUTION of the worm; meta: domain = \"angle\",\n"
    "                         samples_per_rev, revolutions, mean_rpm, reference_tach,\n"
    "                         theta_start_rad, sign_convention, worm_tape, gear_tape\n"
    "  -h, --help             this text\n"
    "\n"
    "example:\n"
    "  gearbench te bench/1200rpm_8Nm.h5 --worm-tach tach_worm --worm-ppr 25 \\\n"
    "      --gear-tach tach_gear --gear-ppr 215 --tape-calibration bench/coastdown.h5 --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option or unknown channel, 65 bad data (NaN, no pulses,\n"
    "missing/extra pulses refused, too short), 66 missing or unreadable input, 73 cannot\n"
    "create the output, 74 I/O error, 78 bad parameter file or --set\n";

enum { OPT_WT = 0x100, OPT_WP, OPT_GT, OPT_GP, OPT_PARAMS, OPT_SET, OPT_PA, OPT_LA, OPT_RW,
       OPT_RG, OPT_ZW, OPT_ZG, OPT_SPR, OPT_CAL, OPT_GCAL, OPT_GCOR, OPT_FALLING, OPT_LINEAR,
       OPT_REPAIR, OPT_NAMES, OPT_JSON };

static const struct option longopts[] = {
    {"worm-tach", required_argument, NULL, OPT_WT},
    {"worm-ppr", required_argument, NULL, OPT_WP},
    {"gear-tach", required_argument, NULL, OPT_GT},
    {"gear-ppr", required_argument, NULL, OPT_GP},
    {"params", required_argument, NULL, OPT_PARAMS},
    {"set", required_argument, NULL, OPT_SET},
    {"pressure-angle-deg", required_argument, NULL, OPT_PA},
    {"lead-angle-deg", required_argument, NULL, OPT_LA},
    {"worm-radius-mm", required_argument, NULL, OPT_RW},
    {"gear-radius-mm", required_argument, NULL, OPT_RG},
    {"worm-starts", required_argument, NULL, OPT_ZW},
    {"gear-teeth", required_argument, NULL, OPT_ZG},
    {"samples-per-rev", required_argument, NULL, OPT_SPR},
    {"tape-calibration", required_argument, NULL, OPT_CAL},
    {"gear-tape-calibration", required_argument, NULL, OPT_GCAL},
    {"gear-tape-correction", no_argument, NULL, OPT_GCOR},
    {"falling", no_argument, NULL, OPT_FALLING},
    {"linear", no_argument, NULL, OPT_LINEAR},
    {"repair", no_argument, NULL, OPT_REPAIR},
    {"names", required_argument, NULL, OPT_NAMES},
    {"json", no_argument, NULL, OPT_JSON},
    {"output", required_argument, NULL, 'o'},
    {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}
};

typedef struct te_args {
    const char *rec, *wt, *gt, *params, *cal, *gcal, *names, *output;
    const char **sets;
    size_t n_sets;
    long wppr, gppr, spr, zw, zg;
    double pa_deg, la_deg, rw_mm, rg_mm;
    int gcor, falling, linear, repair, json;
} te_args;

static void tach_opts(const te_args *a, int ppr, gb_tach_options *o)
{
    gb_tach_options_init(o, ppr);
    o->edges.polarity = a->falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
    o->edges.method = a->linear ? GB_EDGE_LINEAR : GB_EDGE_SINC;
    o->policy = a->repair ? GB_PULSES_REPAIR : GB_PULSES_REFUSE;
}

/* a channel's ppr: the option, else its attribute; 0 if neither (usage error) */
static int channel_ppr(const gb_recording *rec, const char *name, long given)
{
    gb_channel ch;
    if (given > 0)
        return (int)given;
    if (gb_recording_get(rec, name, &ch) != GB_OK)
        return 0;
    return ch.ppr;
}

/* stripe angles of channel `name` in calibration recording `path`, estimated over its
 * revolutions; 0 or the exit code (printed) */
static int calibrate(const te_args *a, const char *path, const char *name, long ppr_opt,
                     double **stripes, int *ppr_out)
{
    int ec = 0;
    const char *load[1] = { name };
    gb_recording *rec = cli_read_recording("te", path, a->names, load, 1, &ec);
    if (rec == NULL)
        return ec;
    gb_channel ch;
    if (gb_recording_get(rec, name, &ch) != GB_OK) {
        ec = cli_fail("te", gb_error_code(), NULL);
        gb_recording_destroy(rec);
        return ec;
    }
    int ppr = channel_ppr(rec, name, ppr_opt);
    if (ppr <= 0) {
        gb_recording_destroy(rec);
        return cli_usage("te", "calibration channel '%s' in '%s' has no ppr attribute: give its ppr",
                         name, path);
    }
    gb_tach_options o;
    tach_opts(a, ppr, &o);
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
            return cli_fail("te", gb_error_code(), NULL);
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
    a->sets = calloc((size_t)argc + 1, sizeof *a->sets);
    if (a->sets == NULL)
        return cli_fail(cmd, GB_ENOMEM, "out of memory");
    int c;
    optind = 1;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":o:h", longopts, NULL)) != -1) {
        int r = GB_OK;
        switch (c) {
        case OPT_WT: a->wt = optarg; break;
        case OPT_GT: a->gt = optarg; break;
        case OPT_WP: r = cli_parse_int("--worm-ppr", optarg, 1, 1000000, &a->wppr); break;
        case OPT_GP: r = cli_parse_int("--gear-ppr", optarg, 1, 1000000, &a->gppr); break;
        case OPT_PARAMS: a->params = optarg; break;
        case OPT_SET: a->sets[a->n_sets++] = optarg; break;
        case OPT_PA: r = cli_parse_double("--pressure-angle-deg", optarg, 0.001, 89.999, &a->pa_deg); break;
        case OPT_LA: r = cli_parse_double("--lead-angle-deg", optarg, 0.001, 89.999, &a->la_deg); break;
        case OPT_RW: r = cli_parse_double("--worm-radius-mm", optarg, 1e-6, 1e6, &a->rw_mm); break;
        case OPT_RG: r = cli_parse_double("--gear-radius-mm", optarg, 1e-6, 1e6, &a->rg_mm); break;
        case OPT_ZW: r = cli_parse_int("--worm-starts", optarg, 1, 1000, &a->zw); break;
        case OPT_ZG: r = cli_parse_int("--gear-teeth", optarg, 1, 100000, &a->zg); break;
        case OPT_SPR: r = cli_parse_int("--samples-per-rev", optarg, 4, 1 << 20, &a->spr); break;
        case OPT_CAL: a->cal = optarg; break;
        case OPT_GCAL: a->gcal = optarg; break;
        case OPT_GCOR: a->gcor = 1; break;
        case OPT_FALLING: a->falling = 1; break;
        case OPT_LINEAR: a->linear = 1; break;
        case OPT_REPAIR: a->repair = 1; break;
        case OPT_NAMES: a->names = optarg; break;
        case OPT_JSON: a->json = 1; break;
        case 'o': a->output = optarg; break;
        case 'h': return -1;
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
    a->rec = argv[optind];
    if (a->wt == NULL || a->gt == NULL)
        return cli_usage(cmd, "--worm-tach CH and --gear-tach CH are required");
    if (strcmp(a->wt, a->gt) == 0)
        return cli_usage(cmd, "the worm and gear tachs are the same channel '%s'", a->wt);
    if (a->spr % 2 != 0)
        return cli_usage(cmd, "--samples-per-rev: %ld is not even", a->spr);
    if (a->gcor && a->gcal != NULL)
        return cli_usage(cmd, "--gear-tape-correction and --gear-tape-calibration exclude each other");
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

typedef struct te_result {
    size_t revs, S;
    double theta_start, mean_rpm, gear_rpm, lead_deg;
    double *tsa, *orders;
    size_t mesh_order;
    const char *worm_tape, *gear_tape;
    size_t missing, extra;
} te_result;

static json_t *te_json(const te_args *a, const te_result *r)
{
    json_t *doc = json_object();
    json_t *jt = gb_json_doubles(r->tsa, r->S), *jo = gb_json_doubles(r->orders, r->S / 2);
    if (doc == NULL || jt == NULL || jo == NULL) {
        json_decref(doc);
        json_decref(jt);
        json_decref(jo);
        return NULL;
    }
    json_object_set_new(doc, "revolutions", json_integer((json_int_t)r->revs));
    json_object_set_new(doc, "samples_per_rev", json_integer((json_int_t)r->S));
    json_object_set_new(doc, "mean_rpm", json_real(r->mean_rpm));
    json_object_set_new(doc, "sign_convention", json_string(sign_text));
    json_object_set_new(doc, "worm_tape", json_string(r->worm_tape));
    json_object_set_new(doc, "te_tsa", jt);
    json_object_set_new(doc, "orders", jo);
    json_object_set_new(doc, "index", json_real(r->orders[r->mesh_order]));
    json_object_set_new(doc, "gear_tape", json_string(r->gear_tape));
    json_object_set_new(doc, "mesh_order", json_integer((json_int_t)r->mesh_order));
    json_object_set_new(doc, "unit", json_string("m"));
    json_object_set_new(doc, "lead_angle_deg", json_real(r->lead_deg));
    json_object_set_new(doc, "gear_mean_rpm", json_real(r->gear_rpm));
    json_object_set_new(doc, "worm_tach", json_string(a->wt));
    json_object_set_new(doc, "gear_tach", json_string(a->gt));
    json_object_set_new(doc, "missing_pulses", json_integer((json_int_t)r->missing));
    json_object_set_new(doc, "extra_pulses", json_integer((json_int_t)r->extra));
    return doc;
}

static int write_output(const te_args *a, const te_result *r)
{
    gb_recording *out = gb_recording_create();
    int rc = out == NULL ? gb_error_set(GB_ENOMEM, "out of memory")
                         : gb_recording_add(out, "te_tsa", "m", (double)r->S, r->tsa, r->S);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "domain", "angle");
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "samples_per_rev", (double)r->S);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "revolutions", (double)r->revs);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "mean_rpm", r->mean_rpm);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "reference_tach", a->wt);
    if (rc == GB_OK) rc = gb_recording_set_meta_number(out, "theta_start_rad", r->theta_start);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "sign_convention", sign_text);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "worm_tape", r->worm_tape);
    if (rc == GB_OK) rc = gb_recording_set_meta_string(out, "gear_tape", r->gear_tape);
    if (rc == GB_OK) {
        gb_write_options wo = { .format = cli_output_format(a->output), .float32 = 0,
                                .deflate_level = -1 };
        rc = gb_recording_write(out, a->output, &wo);
    }
    gb_recording_destroy(out);
    return rc;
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
    gb_tach *worm = NULL, *gear = NULL;
    gb_orders *ord = NULL;
    double *wcal = NULL, *gcal = NULL, *tq = NULL, *te = NULL;
    te_result r;
    memset(&r, 0, sizeof r);
    if ((ec = geometry(&a, &g)) != 0)
        goto done;
    if (g.worm_starts >= (int)(a.spr / 2)) {
        ec = cli_usage(cmd, "the mesh order %d needs more than %ld samples per revolution",
                       g.worm_starts, a.spr);
        goto done;
    }
    const char *load[2] = { a.wt, a.gt };
    if ((rec = cli_read_recording(cmd, a.rec, a.names, load, 2, &ec)) == NULL)
        goto done;
    gb_channel cw, cg;
    if (gb_recording_get(rec, a.wt, &cw) != GB_OK || gb_recording_get(rec, a.gt, &cg) != GB_OK) {
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    int wppr = channel_ppr(rec, a.wt, a.wppr), gppr = channel_ppr(rec, a.gt, a.gppr);
    if (wppr <= 0 || gppr <= 0) {
        ec = cli_usage(cmd, "channel '%s' has no ppr attribute: give %s", wppr <= 0 ? a.wt : a.gt,
                       wppr <= 0 ? "--worm-ppr" : "--gear-ppr");
        goto done;
    }
    int cppr = 0;
    if (a.cal != NULL && (ec = calibrate(&a, a.cal, a.wt, wppr, &wcal, &cppr)) != 0)
        goto done;
    if (a.gcal != NULL && (ec = calibrate(&a, a.gcal, a.gt, gppr, &gcal, &cppr)) != 0)
        goto done;
    gb_tach_options wo, go;
    tach_opts(&a, wppr, &wo);
    tach_opts(&a, gppr, &go);
    wo.tape_angles = wcal;
    go.tape_angles = gcal;
    go.tape_correction = a.gcor;
    if ((worm = gb_tach_from_pulses(cw.data, cw.length, cw.sample_rate, &wo)) == NULL) {
        gb_error_prefix("worm tach '%s': ", a.wt);
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if ((gear = gb_tach_from_pulses(cg.data, cg.length, cg.sample_rate, &go)) == NULL) {
        gb_error_prefix("gear tach '%s': ", a.gt);
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    /* the grid must lie within both tachs' edges */
    const double *tw = gb_tach_edge_times(worm), *tg = gb_tach_edge_times(gear);
    size_t nw = gb_tach_edge_count(worm), ng = gb_tach_edge_count(gear);
    double margin = fmax(0.0, fmax(tg[0], tw[nw - 1] - tg[ng - 1])) * (1.0 + 1e-12) + 1e-12;
    const size_t S = (size_t)a.spr;
    if (gb_tach_angle_grid(worm, S, margin, &r.theta_start, &r.revs, &tq) != GB_OK) {
        gb_error_prefix("worm tach '%s' within the gear tach's edges: ", a.wt);
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    const size_t m = r.revs * S;
    r.S = S;
    r.mesh_order = (size_t)g.worm_starts;
    r.tsa = malloc(S * sizeof *r.tsa);
    r.orders = malloc(S / 2 * sizeof *r.orders);
    te = malloc(m * sizeof *te);
    if (r.tsa == NULL || r.orders == NULL || te == NULL) {
        ec = cli_fail(cmd, GB_ENOMEM, "out of memory");
        goto done;
    }
    int rc = gb_te_compute(worm, gear, &g, tq, m, te);
    if (rc == GB_OK)
        rc = gb_tsa_compute(te, r.revs, S, r.tsa);
    if (rc == GB_OK && (ord = gb_orders_create(S)) == NULL)
        rc = gb_error_code();
    if (rc == GB_OK)
        rc = gb_orders_execute(ord, r.tsa, r.orders, NULL);
    if (rc != GB_OK) {
        ec = cli_fail(cmd, rc, NULL);
        goto done;
    }
    r.mean_rpm = m > 1 ? 60.0 * ((double)(m - 1) / (double)S) / (tq[m - 1] - tq[0]) : gb_tach_mean_rpm(worm);
    r.gear_rpm = gb_tach_mean_rpm(gear);
    double lambda = g.lead_angle_rad;
    if (isnan(lambda) || lambda == 0.0)
        lambda = atan((double)g.worm_starts / g.gear_teeth * g.gear_radius_m / g.worm_radius_m);
    r.lead_deg = lambda * 180.0 / M_PI;
    r.worm_tape = wcal != NULL ? "calibrated" : "uncorrected";
    r.gear_tape = gcal != NULL ? "calibrated" : a.gcor ? "corrected" : "uncorrected";
    r.missing = gb_tach_report(worm)->missing + gb_tach_report(gear)->missing;
    r.extra = gb_tach_report(worm)->extra + gb_tach_report(gear)->extra;
    if (a.output != NULL && write_output(&a, &r) != GB_OK) {
        ec = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (a.json) {
        ec = cli_print_json(cmd, te_json(&a, &r));
    } else {
        printf("te from '%s' (worm, %d ppr) and '%s' (gear, %d ppr): %zu worm revolutions of %zu "
               "samples, mean %.2f rpm\n", a.wt, wppr, a.gt, gppr, r.revs, S, r.mean_rpm);
        printf("worm tape %s, gear tape %s; sign: %s\n", r.worm_tape, r.gear_tape, sign_text);
        double lo = INFINITY, hi = -INFINITY;
        for (size_t j = 0; j < S; j++) {
            lo = fmin(lo, r.tsa[j]);
            hi = fmax(hi, r.tsa[j]);
        }
        printf("TE TSA peak-to-peak %.6g m; index (order %zu) %.6g m\n", hi - lo, r.mesh_order,
               r.orders[r.mesh_order]);
        printf("order amplitude_m\n");
        for (size_t k = 1; k <= 10 && k < S / 2; k++)
            printf("%zu %.6g\n", k, r.orders[k]);
        ec = cli_finish_stdout(cmd);
    }
done:
    gb_orders_destroy(ord);
    gb_tach_destroy(worm);
    gb_tach_destroy(gear);
    gb_recording_destroy(rec);
    free(wcal);
    free(gcal);
    free(tq);
    free(te);
    free(r.tsa);
    free(r.orders);
    free(a.sets);
    return ec;
}

const gb_command gb_cmd_te = { "te", "transmission error from the worm and gear tachs (Eq. 22)",
                               usage_text, run_te };
