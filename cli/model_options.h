/* cli/model_options.h — the model options every model command shares (simulate, modes,
 * contributions, sweep; README.md): --params FILE, --set section.key=value
 * (repeatable), --speed-rpm R, --torque-nm T, --duration S. A command includes the
 * group in its table (options.h) at the offset of its cli_model_options:
 *
 *   typedef struct { cli_model_options mo; int json; } my_args;
 *   static const cli_option opts[] = { CLI_GROUP(my_args, mo, cli_model_table, "", 0), ... };
 *   cli_model_options_init(&a.mo);  cli_parse(&gb_cmd_my, argc, argv, &a);
 *   gb_params p; int rc = cli_model_params("modes", &a.mo, &p);   // 0 or an exit code
 *
 * Order of application: the file (the data folder's worm-gear.ini without --params), then each
 * --set in command-line order, then --speed-rpm, --torque-nm and --duration. */
#ifndef GEARBENCH_CLI_MODEL_OPTIONS_H
#define GEARBENCH_CLI_MODEL_OPTIONS_H

#include <stddef.h>

#include "gearbench/model.h"
#include "options.h"

typedef struct cli_model_options {
    const char *params;      /* --params, NULL: the default file */
    cli_strings sets;        /* --set values, in order (pointers into argv) */
    double speed_rpm;        /* NAN when not given */
    double torque_nm;
    double duration_s;
} cli_model_options;

void cli_model_options_init(cli_model_options *o);
void cli_model_options_free(cli_model_options *o);

/* The group's table: --params, --set, --speed-rpm, --torque-nm, --duration (in this
 * order, for a mask). A number that is not one is a usage error (64); one outside
 * its parameter's physical range a configuration error (78), as from the file. */
extern const cli_option cli_model_table[];
/* the mask of --params and --set only (commands with no operating point) */
#define CLI_MODEL_FILE_ONLY 0x3u

/* The gearbox geometry overrides te and stiffness share (NAN / 0: not given; the
 * lead angle is otherwise derived from the radii, as the model does). */
typedef struct cli_geometry {
    double pressure_angle_deg, lead_angle_deg, worm_radius_mm, gear_radius_mm;
    long worm_starts, gear_teeth;
} cli_geometry;
void cli_geometry_init(cli_geometry *g);
/* --pressure-angle-deg, --lead-angle-deg, --worm-radius-mm, --gear-radius-mm,
 * --worm-starts, --gear-teeth (in this order, for a mask) */
extern const cli_option cli_geometry_table[];
#define CLI_GEOMETRY_ANGLES_RADII 0xfu

/* The speed and torque laws (docs/model.md "Speed and torque laws"): --speed-profile
 * FILE|ramp:RPM0:RPM1:SECONDS and --torque-profile FILE|ramp:NM0:NM1:SECONDS, for
 * simulate and campbell. A ramp's syntax is checked when parsed (64; out of range 78). */
typedef struct cli_laws {
    const char *speed_profile, *torque_profile;   /* NULL: the parameter file's */
} cli_laws;
extern const cli_option cli_law_table[];
/* The laws into *p (after cli_model_params): the law and its constant (--speed-rpm /
 * --torque-nm in o) together are a usage error (64); then gb_params_validate (78).
 * Returns 0 or the exit code after printing. */
int cli_laws_apply(const char *cmd, const cli_laws *l, const cli_model_options *o, gb_params *p);

/* Build *p: gb_params_init, load the file, apply the options, validate; print the
 * parameter warnings on stderr ("gearbench CMD: warning: ..."). Returns 0, or the
 * exit code after printing the error (66 missing file, 78 bad file / --set / value). */
int cli_model_params(const char *cmd, const cli_model_options *o, gb_params *p);

#endif
