/* gearbench stiffness: the mesh stiffness surface from averaged FE displacements
 * (paper section 3, Eqs. 19-21, Fig. 12; docs/model.md), and a summary of a surface
 * file (grid, stiffness per pitch fraction, the low/high stiffness zones). */
#include "cli.h"
#include "model_options.h"

#include "gearbench/geometry.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char description[] =
    "Turn averaged FE displacements into the mesh stiffness surface k_m(p, delta) the\n"
    "model uses (paper Eqs. 19-21, Fig. 12), or summarise a surface file.\n"
    "\n"
    "FE.csv has one row per (pitch fraction, worm torque), a full pitch x torque grid:\n"
    "  pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg   (displacements in m)\n"
    "theta = u_theta / r_FE (Eq. 21), x_r by Eq. 20 as printed (x_r > 0 is compression\n"
    "under the applied worm torque: the worm turns by a negative uthw), k_m = T / (R_w x_r)\n"
    "(Eq. 19). Per pitch position the torque is a monotone cubic of x_r, resampled on\n"
    "log-spaced compressions spanning the range every position covers; then periodic\n"
    "interpolation onto uniform pitch fractions i / N. Without -o the surface CSV goes\n"
    "to stdout; with -o a summary is printed (text, or JSON with --json).\n";

static const char epilog[] =
    "output: -o FILE writes the surface (long-form CSV pitch_fraction,delta_m,\n"
    "stiffness_N_per_m), atomically; --json prints the summary (with -o or --surface) as\n"
    "one JSON document.\n"
    "\n"
    "exit codes: 0 ok, 64 usage, 65 bad data (with the file and line), 66 cannot open\n"
    "input, 73 cannot create output, 74 I/O error, 78 bad parameter file\n"
    "\n"
    "examples:\n"
    "  gearbench stiffness datasets/fe-displacements-estimate.csv -o datasets/mesh-stiffness.csv\n"
    "  gearbench stiffness --surface datasets/mesh-stiffness.csv\n";

typedef struct stiffness_args {
    const char *fe, *params, *surface;
    cli_output o;
    long np, nd;
    double r_few, r_feg;
    cli_geometry geo;
} stiffness_args;

static const cli_option options[] = {
    CLI_PATH("params", 0, stiffness_args, params, "FILE",
             "geometry from FILE's [gearbox] (default: the shipped worm-gear.ini of the data "
             "folder, else the paper's gearbox)"),
    CLI_DOUBLE("r-fe-worm", 0, stiffness_args, r_few, 1e-9, 10.0, 0, "M",
               "radius of the worm's result nodes, m (default 1.0e-4, Table 6)"),
    CLI_DOUBLE("r-fe-gear", 0, stiffness_args, r_feg, 1e-9, 10.0, 0, "M",
               "radius of the gear's result nodes, m (default 3.5e-4, Table 6)"),
    CLI_INT("pitch-points", 0, stiffness_args, np, 1, 100000, 0, "N",
            "pitch fractions in the surface (default 48)"),
    CLI_INT("delta-points", 0, stiffness_args, nd, 2, 100000, 0, "N",
            "compressions in the surface (default 16)"),
    CLI_PATH("surface", 0, stiffness_args, surface, "FILE", "summarise a surface file instead"),
    CLI_GROUP(stiffness_args, o, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_GROUP(stiffness_args, geo, cli_geometry_table, "", CLI_GEOMETRY_ANGLES_RADII),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("FE.csv", stiffness_args, fe, CLI_OPTIONAL, NULL,
            "averaged FE displacements, one row per (pitch fraction, worm torque)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_stiffness;

static const char *base_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* The per-pitch statistics of the grid and the zones, as JSON. */
static json_t *surface_json(const gb_mesh_surface *s)
{
    size_t np, nd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(s, &np, &nd, &p, &d, &k);
    double kmin = INFINITY, kmax = -INFINITY, ksum = 0.0;
    json_t *rows = json_array();
    for (size_t i = 0; i < np; i++) {
        double lo = INFINITY, hi = -INFINITY, sum = 0.0;
        for (size_t j = 0; j < nd; j++) {
            double v = k[i * nd + j];
            lo = fmin(lo, v);
            hi = fmax(hi, v);
            sum += v;
        }
        kmin = fmin(kmin, lo);
        kmax = fmax(kmax, hi);
        ksum += sum;
        json_array_append_new(rows, json_pack("{s:f, s:f, s:f, s:f}", "pitch_fraction", p[i],
                                              "min_N_per_m", lo, "max_N_per_m", hi,
                                              "mean_N_per_m", sum / (double)nd));
    }
    gb_mesh_zone zones[64];
    size_t nz = 0;
    json_t *zj = json_array();
    if (gb_mesh_surface_zones(s, zones, 64, &nz) == GB_OK)
        for (size_t z = 0; z < nz && z < 64; z++)
            json_array_append_new(zj, json_pack("{s:s, s:f, s:f, s:f}", "kind",
                                                zones[z].high ? "high" : "low", "p_start",
                                                zones[z].p_start, "p_end", zones[z].p_end,
                                                "mean_N_per_m", zones[z].mean_N_per_m));
    return json_pack("{s:I, s:I, s:f, s:f, s:f, s:f, s:f, s:o, s:o}", "pitch_points",
                     (json_int_t)np, "delta_points", (json_int_t)nd, "delta_min_m", d[0],
                     "delta_max_m", d[nd - 1], "stiffness_min_N_per_m", kmin,
                     "stiffness_max_N_per_m", kmax, "stiffness_mean_N_per_m",
                     ksum / (double)(np * nd), "pitch", rows, "zones", zj);
}

static void print_text(const char *label, const gb_mesh_surface *s)
{
    json_t *j = surface_json(s);
    printf("mesh stiffness surface %s: %lld pitch x %lld delta points\n", label,
           (long long)json_integer_value(json_object_get(j, "pitch_points")),
           (long long)json_integer_value(json_object_get(j, "delta_points")));
    printf("delta %.4g .. %.4g um; stiffness %.4g .. %.4g N/m, mean %.4g N/m\n",
           1e6 * json_real_value(json_object_get(j, "delta_min_m")),
           1e6 * json_real_value(json_object_get(j, "delta_max_m")),
           json_real_value(json_object_get(j, "stiffness_min_N_per_m")),
           json_real_value(json_object_get(j, "stiffness_max_N_per_m")),
           json_real_value(json_object_get(j, "stiffness_mean_N_per_m")));
    json_t *zones = json_object_get(j, "zones");
    printf("zones of the mean stiffness over delta, split at its mid level:\n");
    for (size_t z = 0; z < json_array_size(zones); z++) {
        json_t *e = json_array_get(zones, z);
        int high = strcmp(json_string_value(json_object_get(e, "kind")), "high") == 0;
        printf("  %-4s p %.3f .. %.3f  mean %.4g N/m  (%s)\n", high ? "high" : "low",
               json_real_value(json_object_get(e, "p_start")),
               json_real_value(json_object_get(e, "p_end")),
               json_real_value(json_object_get(e, "mean_N_per_m")),
               json_array_size(zones) == 1 ? "uniform"
               : high ? "more teeth in contact: triple contact in the paper's gearbox"
                      : "fewer teeth in contact: double contact in the paper's gearbox");
    }
    printf("pitch_fraction  min_N_per_m  max_N_per_m  mean_N_per_m\n");
    json_t *rows = json_object_get(j, "pitch");
    for (size_t i = 0; i < json_array_size(rows); i++) {
        json_t *e = json_array_get(rows, i);
        printf("%14.6f  %11.4e  %11.4e  %12.4e\n",
               json_real_value(json_object_get(e, "pitch_fraction")),
               json_real_value(json_object_get(e, "min_N_per_m")),
               json_real_value(json_object_get(e, "max_N_per_m")),
               json_real_value(json_object_get(e, "mean_N_per_m")));
    }
    json_decref(j);
}

/* The '#' lines that open the FE file (its provenance), joined with '\n'. */
static char *leading_comments(const char *path)
{
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return NULL;
    char *out = NULL, *line = NULL;
    size_t size = 0, cap = 0;
    FILE *mem = open_memstream(&out, &size);
    if (mem == NULL) {
        fclose(f);
        return NULL;
    }
    while (getline(&line, &cap, f) > 0 && line[0] == '#') {
        const char *t = line + 1;
        if (*t == ' ')
            t++;
        fputs("  ", mem);
        fwrite(t, 1, strcspn(t, "\r\n"), mem);
        fputc('\n', mem);
    }
    free(line);
    fclose(f);
    fclose(mem);
    return out;
}

static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

static int run_summary(const char *cmd, const char *path, int json)
{
    gb_mesh_surface *s = gb_mesh_surface_load(path);
    if (s == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    int rc;
    if (json) {
        json_t *doc = json_pack("{s:o, s:o}", "surface", gb_json_text(path), "summary", surface_json(s));
        rc = cli_print_json(cmd, doc);
    } else {
        char label[4200];
        snprintf(label, sizeof label, "'%s'", path);
        print_text(label, s);
        rc = cli_finish_stdout(cmd);
    }
    gb_mesh_surface_destroy(s);
    return rc;
}

static int run(int argc, char **argv)
{
    const char *cmd = "stiffness";
    stiffness_args a = { .np = 48, .nd = 16, .r_few = 1.0e-4, .r_feg = 3.5e-4 };
    cli_geometry_init(&a.geo);
    int prc = cli_parse(&gb_cmd_stiffness, argc, argv, &a);
    if (prc != 0)
        return prc < 0 ? 0 : prc;
    const char *out = a.o.path, *params = a.params, *surface = a.surface;
    int json = a.o.json;
    long np = a.np, nd = a.nd;
    double r_few = a.r_few, r_feg = a.r_feg;
    double phi = a.geo.pressure_angle_deg, lambda = a.geo.lead_angle_deg;
    double rw = a.geo.worm_radius_mm, rg = a.geo.gear_radius_mm;
    if (surface != NULL) {
        if (a.fe != NULL)
            return cli_usage(cmd, "--surface takes no FE file ('%s')", a.fe);
        if (out != NULL)
            return cli_usage(cmd, "--surface only summarises; -o is for an FE input");
        return run_summary(cmd, surface, json);
    }
    if (a.fe == NULL)
        return cli_usage(cmd, "no FE file given");
    const char *fe = a.fe;
    if (json && out == NULL)
        return cli_usage(cmd, "--json needs -o (without -o the surface itself goes to stdout)");
    if (out != NULL && same_file(fe, out))
        return cli_usage(cmd, "refusing to overwrite the input '%s'", fe);

    /* geometry: the parameter file's [gearbox], then the explicit overrides */
    gb_params prm;
    gb_params_init(&prm);
    char def[GB_PATH_MAX];
    if (params == NULL && gb_params_default_path(def, sizeof def) == GB_OK)
        params = def;
    if (params != NULL && gb_params_load(&prm, params) != GB_OK)
        return cli_fail(cmd, gb_error_code(), NULL);
    /* the [gearbox] keys this command uses, checked here: gb_params_validate would
     * also demand a usable mesh stiffness source, which this command makes */
    const char *src = params ? params : "the built-in gearbox";
    if (isnan(phi) && !(prm.pressure_angle_rad > 0.0 && prm.pressure_angle_rad < M_PI / 2))
        return cli_fail(cmd, GB_ECONFIG, "%s: gearbox.pressure_angle_deg = %g is not in (0, 90)", src,
                        prm.pressure_angle_rad * 180.0 / M_PI);
    if (isnan(rw) && !(prm.worm_radius_m > 0.0))
        return cli_fail(cmd, GB_ECONFIG, "%s: gearbox.worm_radius_mm = %g is not positive", src,
                        prm.worm_radius_m * 1e3);
    if (isnan(rg) && !(prm.gear_radius_m > 0.0))
        return cli_fail(cmd, GB_ECONFIG, "%s: gearbox.gear_radius_mm = %g is not positive", src,
                        prm.gear_radius_m * 1e3);
    if (isnan(lambda) && !(prm.worm_starts >= 1 && prm.gear_teeth >= 1))
        return cli_fail(cmd, GB_ECONFIG, "%s: gearbox.worm_starts = %d and gear_teeth = %d must be >= 1",
                        src, prm.worm_starts, prm.gear_teeth);
    gb_fe_geometry g = {
        .pressure_angle_rad = isnan(phi) ? prm.pressure_angle_rad : phi * M_PI / 180.0,
        .worm_radius_m = isnan(rw) ? prm.worm_radius_m : rw * 1e-3,
        .gear_radius_m = isnan(rg) ? prm.gear_radius_m : rg * 1e-3,
        .r_fe_worm_m = r_few, .r_fe_gear_m = r_feg,
    };
    /* like the model: lambda from the radii unless given on the command line */
    double derived = gb_worm_lead_angle(prm.worm_starts, prm.gear_teeth, g.worm_radius_m,
                                        g.gear_radius_m);
    g.lead_angle_rad = isnan(lambda) ? derived : lambda * M_PI / 180.0;
    if (!isnan(lambda) && fabs(g.lead_angle_rad / derived - 1.0) > 1e-3)
        fprintf(stderr, "gearbench %s: warning: --lead-angle-deg %g disagrees with "
                "tan(lambda) = Z_w R_g / (Z_g R_w) = %.4f deg by more than 0.1 %%\n", cmd,
                lambda, derived * 180.0 / M_PI);

    gb_mesh_surface *s = gb_mesh_surface_from_fe(fe, &g, (size_t)np, (size_t)nd);
    if (s == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    char *fe_comments = leading_comments(fe);
    char *comment = NULL;
    size_t clen = 0;
    FILE *cm = open_memstream(&comment, &clen);
    if (cm == NULL) {
        gb_mesh_surface_destroy(s);
        free(fe_comments);
        return cli_fail(cmd, GB_ENOMEM, "out of memory");
    }
    fprintf(cm, "mesh stiffness surface k_m(p, delta) made by 'gearbench stiffness' from '%s'\n"
                "(paper Eqs. 19-21: theta = u_theta / r_FE, x_r by Eq. 20, k_m = T / (R_w x_r);\n"
                "monotone in delta per pitch position, periodic in p; paper Fig. 12)\n"
                "geometry: phi_n %.6g deg, lambda %.6g deg, R_w %.6g mm, R_g %.6g mm, "
                "r_FE,w %.6g m, r_FE,g %.6g m; grid %ld pitch x %ld delta\n",
            base_name(fe), g.pressure_angle_rad * 180.0 / M_PI, g.lead_angle_rad * 180.0 / M_PI,
            g.worm_radius_m * 1e3, g.gear_radius_m * 1e3, g.r_fe_worm_m, g.r_fe_gear_m, np, nd);
    if (fe_comments != NULL && fe_comments[0] != '\0')
        fprintf(cm, "the FE file says:\n%s", fe_comments);
    fclose(cm);
    free(fe_comments);
    /* no trailing newline: it would become an empty '#' line */
    if (clen > 0 && comment[clen - 1] == '\n')
        comment[clen - 1] = '\0';

    int rc;
    if (out == NULL) {
        rc = gb_mesh_surface_print(s, stdout, comment);
        rc = rc == GB_OK ? cli_finish_stdout(cmd) : cli_fail(cmd, rc, NULL);
    } else if ((rc = gb_mesh_surface_write_comment(s, out, comment)) != GB_OK) {
        rc = cli_fail(cmd, rc, NULL);
    } else if (json) {
        gb_fe_point *pt = NULL;
        size_t n = 0, npos_fe = 0, nt = 0;
        json_t *fej = json_array();
        if (gb_fe_read(fe, &g, &pt, &n, &npos_fe, &nt) == GB_OK)
            for (size_t i = 0; i < n; i++)
                json_array_append_new(fej, json_pack("{s:f, s:f, s:f, s:f}", "pitch_fraction",
                                                     pt[i].pitch_fraction, "torque_Nm", pt[i].torque_Nm,
                                                     "x_r_m", pt[i].x_r_m, "k_N_per_m", pt[i].k_N_per_m));
        free(pt);
        json_t *doc = json_pack("{s:o, s:o, s:{s:f, s:f, s:f, s:f, s:f, s:f}, s:{s:I, s:I, s:o}, s:o}",
                                "input", gb_json_text(fe), "output", gb_json_text(out), "geometry",
                                "pressure_angle_deg", g.pressure_angle_rad * 180.0 / M_PI,
                                "lead_angle_deg", g.lead_angle_rad * 180.0 / M_PI,
                                "worm_radius_mm", g.worm_radius_m * 1e3,
                                "gear_radius_mm", g.gear_radius_m * 1e3,
                                "r_fe_worm_m", g.r_fe_worm_m, "r_fe_gear_m", g.r_fe_gear_m,
                                "fe", "positions", (json_int_t)npos_fe, "torques", (json_int_t)nt,
                                "points", fej, "summary", surface_json(s));
        rc = cli_print_json(cmd, doc);
    } else {
        char label[4200];
        snprintf(label, sizeof label, "'%s' (from '%s')", out, fe);
        print_text(label, s);
        rc = cli_finish_stdout(cmd);
    }
    free(comment);
    gb_mesh_surface_destroy(s);
    return rc;
}

const gb_command gb_cmd_stiffness = {
    .name = "stiffness", .summary = "mesh stiffness surface from FE displacements (Eqs. 19-21); surface summary",
    .synopsis = "FE.csv [-o SURFACE.csv] [options]\n--surface SURFACE.csv [--json]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run };
