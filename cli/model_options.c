/* The model options shared by simulate, modes, contributions and sweep (see
 * model_options.h): parsing inside the commands' getopt loops and building the
 * parameters from the file, --set and the operating-point shortcuts. */
#include "model_options.h"

#include "cli.h"

#include <errno.h>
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
    free(o->sets);
    o->sets = NULL;
    o->n_sets = o->cap_sets = 0;
}

static int model_number(const char *cmd, const char *opt, const char *key, const char *arg,
                        double *out)
{
    char *end;
    errno = 0;
    double v = strtod(arg, &end);
    if (arg[0] == '\0' || *end != '\0' || errno != 0 || !isfinite(v))
        return cli_usage(cmd, "%s: '%s' is not a number", opt, arg);
    if (gb_params_check_value(key, v) != GB_OK)
        return cli_fail(cmd, GB_ECONFIG, "%s: %s", opt, gb_error_message());
    *out = v;
    return 0;
}

int cli_model_options_parse(cli_model_options *o, const char *cmd, int opt, const char *arg)
{
    switch (opt) {
    case CLI_MODEL_OPT_PARAMS:
        o->params = arg;
        return 0;
    case CLI_MODEL_OPT_SET:
        if (strchr(arg, '=') == NULL)
            return cli_usage(cmd, "--set: '%s' is not SECTION.KEY=VALUE", arg);
        if (o->n_sets == o->cap_sets) {
            size_t cap = o->cap_sets ? 2 * o->cap_sets : 8;
            const char **s = realloc(o->sets, cap * sizeof *s);
            if (s == NULL)
                return cli_fail(cmd, GB_ENOMEM, "out of memory");
            o->sets = s;
            o->cap_sets = cap;
        }
        o->sets[o->n_sets++] = arg;
        return 0;
    /* a number (else usage, 64), then the key's physical range (else config, 78) */
    case CLI_MODEL_OPT_SPEED:
        return model_number(cmd, "--speed-rpm", "operation.worm_speed_rpm", arg, &o->speed_rpm);
    case CLI_MODEL_OPT_TORQUE:
        return model_number(cmd, "--torque-nm", "operation.gear_torque_Nm", arg, &o->torque_nm);
    case CLI_MODEL_OPT_DURATION:
        return model_number(cmd, "--duration", "simulation.duration_s", arg, &o->duration_s);
    default:
        return -1;
    }
}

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
    for (size_t i = 0; i < o->n_sets; i++)
        if (gb_params_set(p, o->sets[i]) != GB_OK)
            return cli_fail(cmd, gb_error_code(), "--set: %s%s", gb_error_message(),
                            cli_param_hint(o->sets[i]));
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
