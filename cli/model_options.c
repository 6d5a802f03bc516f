/* The model options shared by simulate, modes, contributions and sweep (see
 * model_options.h): their table and building the parameters from the file, --set
 * and the operating-point shortcuts. */
#include "model_options.h"

#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void cli_model_options_init(cli_model_options *o)
{
    memset(o, 0, sizeof *o);
    o->speed_rpm = o->torque_nm = o->duration_s = NAN;
}

void cli_model_options_free(cli_model_options *o)
{
    cli_strings_free(&o->sets);
}

/* after a number was stored: its parameter's physical range (else config, 78) */
static const char *const model_keys[] = {
    NULL, NULL, "operation.worm_speed_rpm", "operation.gear_torque_Nm", "simulation.duration_s"};

static int model_range(void *base, const cli_option *o, const char *name, const char *arg)
{
    double v = *(double *)((char *)base + o->offset);
    if (gb_params_check_value(model_keys[o->id], v) != GB_OK) {
        gb_error_prefix("%s: ", name);
        return GB_ECONFIG;
    }
    return GB_OK;
}

const cli_option cli_model_table[] = {
    CLI_SECTION("model options (docs/model.md)"),
    CLI_PATH("params", 0, cli_model_options, params, "FILE",
             "model parameter file (INI, docs/model.md); default: $GEARBENCH_PARAMS, else "
             "worm-gear.ini in the data folder (datasets/ in a build tree, share/gearbench "
             "installed: docs/library.md)"),
    CLI_KEYVAL("set", cli_model_options, sets, "SECTION.KEY=VALUE",
               "override one parameter in file units, e.g. --set damping.beta_s=1e-5 (repeatable, "
               "applied in order)"),
    CLI_DOUBLE("speed-rpm", 0, cli_model_options, speed_rpm, -INFINITY, INFINITY, 0, "R",
               "worm speed, rpm (operation.worm_speed_rpm)", .fn = model_range, .id = 2),
    CLI_DOUBLE("torque-nm", 0, cli_model_options, torque_nm, -INFINITY, INFINITY, 0, "T",
               "resistant torque on the gear, N m (operation.gear_torque_Nm)", .fn = model_range, .id = 3),
    CLI_DOUBLE("duration", 0, cli_model_options, duration_s, -INFINITY, INFINITY, 0, "S",
               "recorded duration, s (simulation.duration_s)", .fn = model_range, .id = 4),
    CLI_END_OPTIONS
};

void cli_geometry_init(cli_geometry *g)
{
    memset(g, 0, sizeof *g);
    g->pressure_angle_deg = g->lead_angle_deg = g->worm_radius_mm = g->gear_radius_mm = NAN;
}

const cli_option cli_geometry_table[] = {
    CLI_SECTION("gearbox geometry (overrides the parameter file's [gearbox])"),
    CLI_DOUBLE("pressure-angle-deg", 0, cli_geometry, pressure_angle_deg, 0.001, 89.999, 0, "A",
               "normal pressure angle phi_n, deg (paper: 20)"),
    CLI_DOUBLE("lead-angle-deg", 0, cli_geometry, lead_angle_deg, 0.001, 89.999, 0, "L",
               "lead angle lambda, deg (default: from the radii, tan(lambda) = Z_w R_g / (Z_g R_w), "
               "as the model does; a file's lead_angle_deg is not used)"),
    CLI_DOUBLE("worm-radius-mm", 0, cli_geometry, worm_radius_mm, 1e-6, 1e6, 0, "R",
               "worm pitch radius R_w, mm (paper: 16)"),
    CLI_DOUBLE("gear-radius-mm", 0, cli_geometry, gear_radius_mm, 1e-6, 1e6, 0, "R",
               "gear pitch radius R_g, mm (paper: 45.2)"),
    CLI_INT("worm-starts", 0, cli_geometry, worm_starts, 1, 1000, 0, "Z", "worm starts Z_w"),
    CLI_INT("gear-teeth", 0, cli_geometry, gear_teeth, 1, 100000, 0, "Z", "gear teeth Z_g"),
    CLI_END_OPTIONS
};

int cli_model_params(const char *cmd, const cli_model_options *o, gb_params *p)
{
    gb_params_init(p);
    char def[GB_PATH_MAX];
    const char *path = o->params;
    if (path == NULL) {
        if (gb_params_default_path(def, sizeof def) != GB_OK)
            return cli_fail(cmd, gb_error_code(), NULL);
        path = def;
    }
    if (gb_params_load(p, path) != GB_OK)
        return cli_fail(cmd, gb_error_code(), NULL);
    for (size_t i = 0; i < o->sets.n; i++)
        if (gb_params_set(p, o->sets.v[i]) != GB_OK)
            return cli_fail(cmd, gb_error_code(), "--set: %s%s", gb_error_message(),
                            cli_param_hint(o->sets.v[i]));
    if (!isnan(o->speed_rpm))
        p->worm_speed_rad_s = o->speed_rpm * 2.0 * M_PI / 60.0;
    if (!isnan(o->torque_nm))
        p->gear_torque_Nm = o->torque_nm;
    if (!isnan(o->duration_s))
        p->duration_s = o->duration_s;
    if (gb_params_validate(p) != GB_OK)
        return cli_fail(cmd, gb_error_code(), NULL);
    char warn[2048];
    if (gb_params_warnings(p, warn, sizeof warn) > 0) {
        char *save = NULL;
        for (char *line = strtok_r(warn, "\n", &save); line != NULL;
             line = strtok_r(NULL, "\n", &save))
            fprintf(stderr, "gearbench %s: warning: %s\n", cmd, line);
    }
    return 0;
}

/* after --speed-profile / --torque-profile: a ramp's syntax and range now (64 / 78); a
 * file is read when the model is built */
static int law_spec(void *base, const cli_option *o, const char *name, const char *arg)
{
    (void)base;
    if (gb_law_check_spec(o->id ? GB_LAW_TORQUE : GB_LAW_SPEED, arg) != GB_OK)
        return gb_error_prefix("%s: ", name);
    return GB_OK;
}

const cli_option cli_law_table[] = {
    CLI_SECTION("speed and torque laws (docs/model.md \"Speed and torque laws\")"),
    CLI_STRING("speed-profile", 0, cli_laws, speed_profile, "FILE|ramp:RPM0:RPM1:SECONDS",
               "drive the motor along a speed law (operation.speed_profile): a linear ramp from "
               "RPM0 at t = 0 to RPM1 at SECONDS, or a CSV of time_s,rpm lines interpolated "
               "linearly; before the first and after the last point the end values; t = 0 is the "
               "first recorded sample (the settling runs at the first speed); every speed in "
               "(0, 30000] rpm", .fn = law_spec, .id = 0),
    CLI_STRING("torque-profile", 0, cli_laws, torque_profile, "FILE|ramp:NM0:NM1:SECONDS",
               "the load torque on the gear along a law (operation.torque_profile), as "
               "--speed-profile: a ramp or a CSV of time_s,torque_Nm lines", .fn = law_spec, .id = 1),
    CLI_END_OPTIONS
};

static int set_law(const char *cmd, char *field, const char *spec)
{
    if (strlen(spec) >= GB_PATH_MAX)
        return cli_usage(cmd, "law '%.40s...' is longer than %d characters", spec, GB_PATH_MAX - 1);
    strcpy(field, spec);
    return 0;
}

int cli_laws_apply(const char *cmd, const cli_laws *l, const cli_model_options *o, gb_params *p)
{
    if (l->speed_profile != NULL && !isnan(o->speed_rpm))
        return cli_usage(cmd, "--speed-profile and --speed-rpm: give the law or the constant, not both");
    if (l->torque_profile != NULL && !isnan(o->torque_nm))
        return cli_usage(cmd, "--torque-profile and --torque-nm: give the law or the constant, not both");
    int rc;
    if (l->speed_profile != NULL && (rc = set_law(cmd, p->speed_profile, l->speed_profile)) != 0)
        return rc;
    if (l->torque_profile != NULL && (rc = set_law(cmd, p->torque_profile, l->torque_profile)) != 0)
        return rc;
    if ((l->speed_profile != NULL || l->torque_profile != NULL) && gb_params_validate(p) != GB_OK)
        return cli_fail(cmd, gb_error_code(), NULL);
    return 0;
}
