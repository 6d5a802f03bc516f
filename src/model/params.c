/* The model's parameter file (docs/model.md): defaults for the paper's gearbox (Tables 3
 * and 7 plus the mass/inertia estimates of docs/model.md), the INI reader (libinih), --set
 * assignments, validation, warnings, and listing/formatting keys for the sweep. One
 * table drives all of them, so a key exists in every path or in none. */
#include "common/ini_line.h"
#include "gearbench/model.h"
#include "gearbench/geometry.h"

#include "gearbench/data.h"
#include "gearbench/error.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

typedef enum key_type {
    T_DOUBLE,     /* finite number, file value * scale = SI */
    T_OPTDOUBLE,  /* same, or empty = NAN (absent) */
    T_INT,
    T_HAND,
    T_ROTATION,
    T_NORMAL,
    T_INTEGRATOR,
    T_PATH,
    T_LAW         /* "" none, "ramp:..." as given, else a path (as T_PATH) */
} key_type;

typedef struct key_def {
    const char *section, *name, *full;
    key_type type;
    size_t offset;
    double scale;
    /* the physical range, in file units, inclusive (docs/model.md "Ranges"); lo > hi:
     * the key has no numeric range (a choice or a path) */
    double lo, hi;
    const char *unit;   /* file unit for messages ("" for a count or a ratio) */
    const char *why;    /* what the range stands for, for messages */
} key_def;

#define OFF(f) offsetof(gb_params, f)
#define DEG (M_PI / 180.0)
#define RPM (2.0 * M_PI / 60.0)
#define NORANGE 1, 0, "", ""

static const key_def keys[] = {
    {"gearbox", "hand", "gearbox.hand", T_HAND, OFF(hand), 1, NORANGE},
    {"gearbox", "rotation", "gearbox.rotation", T_ROTATION, OFF(rotation), 1, NORANGE},
    {"gearbox", "worm_starts", "gearbox.worm_starts", T_INT, OFF(worm_starts), 1, 1, 12, "",
     "worms are cut with 1 to about 8 starts"},
    {"gearbox", "gear_teeth", "gearbox.gear_teeth", T_INT, OFF(gear_teeth), 1, 5, 1000, "",
     "worm wheels have about 20 to 200 teeth"},
    {"gearbox", "module_mm", "gearbox.module_mm", T_DOUBLE, OFF(module_m), 1e-3, 0.05, 100, "mm",
     "ISO 54 modules run from 0.05 to 100 mm"},
    {"gearbox", "pressure_angle_deg", "gearbox.pressure_angle_deg", T_DOUBLE, OFF(pressure_angle_rad), DEG,
     5, 45, "deg", "worm gears use 14.5 to 30 deg"},
    {"gearbox", "lead_angle_deg", "gearbox.lead_angle_deg", T_OPTDOUBLE, OFF(lead_angle_rad), DEG,
     0.5, 60, "deg", "worm lead angles lie between about 1 and 45 deg"},
    {"gearbox", "worm_radius_mm", "gearbox.worm_radius_mm", T_DOUBLE, OFF(worm_radius_m), 1e-3,
     1, 1000, "mm", "a worm from instrument drives to mill gearboxes"},
    {"gearbox", "gear_radius_mm", "gearbox.gear_radius_mm", T_DOUBLE, OFF(gear_radius_m), 1e-3,
     1, 5000, "mm", "a worm wheel from instrument drives to mill gearboxes"},
    {"inertia", "worm_mass_kg", "inertia.worm_mass_kg", T_DOUBLE, OFF(worm_mass_kg), 1,
     1e-3, 1e4, "kg", "from a 1 g instrument worm to a 10 t mill worm"},
    {"inertia", "worm_inertia_kgm2", "inertia.worm_inertia_kgm2", T_DOUBLE, OFF(worm_inertia_kgm2), 1,
     1e-9, 1e3, "kg m^2", "a worm's polar inertia"},
    {"inertia", "gear_mass_kg", "inertia.gear_mass_kg", T_DOUBLE, OFF(gear_mass_kg), 1,
     1e-3, 1e5, "kg", "from a 1 g instrument wheel to a 100 t mill wheel"},
    {"inertia", "gear_inertia_kgm2", "inertia.gear_inertia_kgm2", T_DOUBLE, OFF(gear_inertia_kgm2), 1,
     1e-9, 1e6, "kg m^2", "a wheel's polar inertia"},
#define BEARING 1e5, 1e11, "N/m", "rolling and plain bearings are 1e7 to 1e10 N/m"
    {"stiffness", "bearing_N_per_m", "stiffness.bearing_N_per_m", T_DOUBLE, OFF(bearing_N_per_m), 1, BEARING},
    {"stiffness", "bearing_worm_x_N_per_m", "stiffness.bearing_worm_x_N_per_m", T_OPTDOUBLE, OFF(bearing_worm_N_per_m[0]), 1, BEARING},
    {"stiffness", "bearing_worm_y_N_per_m", "stiffness.bearing_worm_y_N_per_m", T_OPTDOUBLE, OFF(bearing_worm_N_per_m[1]), 1, BEARING},
    {"stiffness", "bearing_worm_z_N_per_m", "stiffness.bearing_worm_z_N_per_m", T_OPTDOUBLE, OFF(bearing_worm_N_per_m[2]), 1, BEARING},
    {"stiffness", "bearing_gear_x_N_per_m", "stiffness.bearing_gear_x_N_per_m", T_OPTDOUBLE, OFF(bearing_gear_N_per_m[0]), 1, BEARING},
    {"stiffness", "bearing_gear_y_N_per_m", "stiffness.bearing_gear_y_N_per_m", T_OPTDOUBLE, OFF(bearing_gear_N_per_m[1]), 1, BEARING},
    {"stiffness", "bearing_gear_z_N_per_m", "stiffness.bearing_gear_z_N_per_m", T_OPTDOUBLE, OFF(bearing_gear_N_per_m[2]), 1, BEARING},
#undef BEARING
    {"stiffness", "shaft_torsional_Nm_per_rad", "stiffness.shaft_torsional_Nm_per_rad", T_DOUBLE, OFF(shaft_torsional_Nm_per_rad), 1,
     1, 1e9, "N m/rad", "couplings and shafts from 1 N m/rad to 1e9 N m/rad"},
    {"stiffness", "mesh_surface", "stiffness.mesh_surface", T_PATH, OFF(mesh_surface), 1, NORANGE},
    {"stiffness", "mesh_constant_N_per_m", "stiffness.mesh_constant_N_per_m", T_DOUBLE, OFF(mesh_constant_N_per_m), 1,
     0, 1e11, "N/m", "0 = use the surface; tooth meshes are 1e7 to 1e10 N/m"},
    {"stiffness", "mesh_scale", "stiffness.mesh_scale", T_DOUBLE, OFF(mesh_scale), 1,
     1e-3, 1e3, "", "a factor on the mesh stiffness (surface or constant), 1 = as given"},
    {"damping", "alpha_per_s", "damping.alpha_per_s", T_DOUBLE, OFF(alpha_per_s), 1,
     0, 1e4, "1/s", "Rayleigh mass damping"},
    {"damping", "beta_s", "damping.beta_s", T_DOUBLE, OFF(beta_s), 1,
     0, 1e-2, "s", "Rayleigh stiffness damping"},
    {"friction", "mu", "friction.mu", T_DOUBLE, OFF(mu), 1, 0, 1, "",
     "a friction coefficient; lubricated worm meshes are 0.01 to 0.15"},
    {"friction", "normal_force", "friction.normal_force", T_NORMAL, OFF(normal_force), 1, NORANGE},
    {"operation", "worm_speed_rpm", "operation.worm_speed_rpm", T_DOUBLE, OFF(worm_speed_rad_s), RPM,
     0, 30000, "rpm", "worm gear drives run below about 15000 rpm"},
    {"operation", "gear_torque_Nm", "operation.gear_torque_Nm", T_DOUBLE, OFF(gear_torque_Nm), 1,
     -1e6, 1e6, "N m", "the largest worm gear drives carry about 1e5 N m"},
    {"operation", "speed_ripple_pct", "operation.speed_ripple_pct", T_DOUBLE, OFF(speed_ripple_fraction), 1e-2,
     0, 50, "%", "the speed never reverses within a ripple cycle"},
    {"operation", "speed_ripple_hz", "operation.speed_ripple_hz", T_DOUBLE, OFF(speed_ripple_Hz), 1,
     0, 1e5, "Hz", "0 = none"},
    {"operation", "speed_ripple_order", "operation.speed_ripple_order", T_DOUBLE, OFF(speed_ripple_order), 1,
     0, 1000, "", "orders of the worm revolution; 0 = none"},
    {"operation", "speed_profile", "operation.speed_profile", T_LAW, OFF(speed_profile), GB_LAW_SPEED, NORANGE},
    {"operation", "torque_profile", "operation.torque_profile", T_LAW, OFF(torque_profile), GB_LAW_TORQUE, NORANGE},
    {"simulation", "integrator", "simulation.integrator", T_INTEGRATOR, OFF(integrator), 1, NORANGE},
    {"simulation", "step_s", "simulation.step_s", T_DOUBLE, OFF(step_s), 1,
     1e-9, 1e-2, "s", "the rk4 step: below 1 ns is rounding, above 10 ms misses every mesh period"},
    {"simulation", "rtol", "simulation.rtol", T_DOUBLE, OFF(rtol), 1,
     1e-12, 0.1, "", "below 1e-12 the rounding of doubles dominates, above 10 % nothing is resolved"},
    {"simulation", "atol", "simulation.atol", T_DOUBLE, OFF(atol), 1,
     1e-20, 1e-3, "m or rad", "an absolute tolerance on vibrations of nm and urad"},
    {"simulation", "duration_s", "simulation.duration_s", T_DOUBLE, OFF(duration_s), 1,
     1e-4, 86400, "s", "up to a day of simulated time"},
    {"simulation", "settle_s", "simulation.settle_s", T_DOUBLE, OFF(settle_s), 1,
     0, 3600, "s", "up to an hour of settling"},
    {"simulation", "sample_rate_Hz", "simulation.sample_rate_Hz", T_DOUBLE, OFF(sample_rate_Hz), 1,
     1, 1e7, "Hz", "acquisition rates from 1 Hz to 10 MHz"},
    {"simulation", "worm_ppr", "simulation.worm_ppr", T_INT, OFF(worm_ppr), 1,
     1, 100000, "", "encoders and tapes have up to about 1e5 pulses per revolution"},
    {"simulation", "gear_ppr", "simulation.gear_ppr", T_INT, OFF(gear_ppr), 1,
     1, 100000, "", "encoders and tapes have up to about 1e5 pulses per revolution"},
};
#undef NORANGE
enum { NKEYS = sizeof keys / sizeof keys[0] };

int gb_params_init(gb_params *p)
{
    memset(p, 0, sizeof *p);
    p->hand = 1;
    p->rotation = 1;
    p->worm_starts = 1;
    p->gear_teeth = 30;
    p->module_m = 3e-3;
    p->pressure_angle_rad = 20.0 * DEG;
    p->lead_angle_rad = NAN;
    p->worm_radius_m = 16e-3;
    p->gear_radius_m = 45.2e-3;
    p->worm_mass_kg = 0.8;
    p->worm_inertia_kgm2 = 6e-5;
    p->gear_mass_kg = 0.9;
    p->gear_inertia_kgm2 = 9e-4;
    p->bearing_N_per_m = 1e8;
    for (int i = 0; i < 3; i++)
        p->bearing_worm_N_per_m[i] = p->bearing_gear_N_per_m[i] = NAN;
    p->shaft_torsional_Nm_per_rad = 5.5e5;
    p->mesh_surface[0] = '\0';
    p->mesh_constant_N_per_m = 0.0;
    p->mesh_scale = 1.0;
    p->alpha_per_s = 1.0;
    p->beta_s = 5e-4;
    p->mu = 0.05;
    p->normal_force = GB_NORMAL_TOTAL;
    p->worm_speed_rad_s = 1200.0 * RPM;
    p->gear_torque_Nm = 8.0;
    p->speed_ripple_fraction = p->speed_ripple_Hz = p->speed_ripple_order = 0.0; /* none */
    p->integrator = GB_INTEGRATOR_RADAU5; /* README "The default integrator" */
    p->step_s = 1e-5;
    p->rtol = 1e-6;
    p->atol = 1e-12;
    p->duration_s = 1.0;
    p->settle_s = 0.1;
    p->sample_rate_Hz = 25600.0;
    p->worm_ppr = 25;
    p->gear_ppr = 215;
    return GB_OK;
}

static const key_def *find_key(const char *section, const char *name)
{
    for (size_t i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].name, name) == 0)
            return &keys[i];
    return NULL;
}

static int section_known(const char *section)
{
    for (size_t i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0)
            return 1;
    return 0;
}

/* The range check of one value in file units: GB_ECONFIG "key = v unit is outside
 * [lo, hi] unit (why)". `slack` widens the range relatively (values that went through
 * a unit conversion and back). */
static int check_range(const key_def *k, double v, double slack)
{
    if (k->lo > k->hi)
        return GB_OK;
    double lo = k->lo - slack * fabs(k->lo), hi = k->hi + slack * fabs(k->hi);
    if (v >= lo && v <= hi)
        return GB_OK;
    const char *sp = k->unit[0] ? " " : "";
    return gb_error_set(GB_ECONFIG, "%s = %.6g%s%s is outside [%g, %g]%s%s (%s)", k->full, v, sp,
                        k->unit, k->lo, k->hi, sp, k->unit, k->why);
}

static const key_def *find_full(const char *key)
{
    for (size_t i = 0; key != NULL && i < NKEYS; i++)
        if (strcmp(keys[i].full, key) == 0)
            return &keys[i];
    return NULL;
}

int gb_params_range(const char *key, double *lo, double *hi, const char **unit)
{
    const key_def *k = find_full(key);
    if (k == NULL)
        return gb_error_set(GB_ECONFIG, "unknown parameter '%s'", key != NULL ? key : "(null)");
    if (k->lo > k->hi)
        return gb_error_set(GB_EINVAL, "parameter '%s' has no numeric range", key);
    if (lo) *lo = k->lo;
    if (hi) *hi = k->hi;
    if (unit) *unit = k->unit;
    return GB_OK;
}

int gb_params_check_value(const char *key, double value)
{
    const key_def *k = find_full(key);
    if (k == NULL)
        return gb_error_set(GB_ECONFIG, "unknown parameter '%s'", key != NULL ? key : "(null)");
    return check_range(k, value, 0.0);
}

/* A law's error as a configuration error naming the key (the law's message kept). */
static int law_error(const char *key)
{
    char msg[512];
    snprintf(msg, sizeof msg, "%s", gb_error_message());
    return gb_error_set(GB_ECONFIG, "%s: %s", key, msg);
}

/* Strict number: the whole (trimmed) value, finite. */
static int parse_number(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    while (*end == ' ' || *end == '\t')
        end++;
    if (s[0] == '\0' || *end != '\0' || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

/* Set one key from its file-unit text; `base` is the folder relative paths are
 * resolved against (NULL: as given). Messages name "section.key"; the caller adds
 * the file:line context. */
static int apply(gb_params *p, const key_def *k, const char *value, const char *base)
{
    char *field = (char *)p + k->offset;
    double d;
    switch (k->type) {
    case T_DOUBLE:
    case T_OPTDOUBLE:
        if (k->type == T_OPTDOUBLE && (value[0] == '\0' || strcasecmp(value, "none") == 0)) {
            *(double *)field = NAN;
            return GB_OK;
        }
        if (parse_number(value, &d) != 0)
            return gb_error_set(GB_ECONFIG, "%s.%s: '%s' is not a number", k->section, k->name,
                                value);
        if (check_range(k, d, 0.0) != GB_OK)
            return GB_ECONFIG;
        *(double *)field = d * k->scale;
        return GB_OK;
    case T_INT: {
        if (parse_number(value, &d) != 0 || d != floor(d))
            return gb_error_set(GB_ECONFIG, "%s.%s: '%s' is not an integer", k->section, k->name,
                                value);
        if (check_range(k, d, 0.0) != GB_OK)
            return GB_ECONFIG;
        *(int *)field = (int)d;
        return GB_OK;
    }
    case T_HAND:
        if (strcasecmp(value, "right") == 0)
            *(int *)field = 1;
        else if (strcasecmp(value, "left") == 0)
            *(int *)field = -1;
        else
            return gb_error_set(GB_ECONFIG, "%s.%s: '%s' is not 'right' or 'left'", k->section,
                                k->name, value);
        return GB_OK;
    case T_ROTATION:
        if (strcasecmp(value, "cw") == 0)
            *(int *)field = 1;
        else if (strcasecmp(value, "ccw") == 0)
            *(int *)field = -1;
        else
            return gb_error_set(GB_ECONFIG, "%s.%s: '%s' is not 'cw' or 'ccw'", k->section,
                                k->name, value);
        return GB_OK;
    case T_NORMAL:
        if (strcasecmp(value, "total") == 0)
            *(gb_normal_force *)field = GB_NORMAL_TOTAL;
        else if (strcasecmp(value, "elastic") == 0)
            *(gb_normal_force *)field = GB_NORMAL_ELASTIC;
        else
            return gb_error_set(GB_ECONFIG, "%s.%s: '%s' is not 'total' or 'elastic'",
                                k->section, k->name, value);
        return GB_OK;
    case T_INTEGRATOR:
        if (gb_integrator_parse(value, (gb_integrator_kind *)field) != GB_OK)
            return gb_error_set(GB_ECONFIG, "%s.%s: '%s' is not 'cvode', 'radau5' or 'rk4'",
                                k->section, k->name, value);
        return GB_OK;
    case T_LAW:
        if (strcasecmp(value, "none") == 0)
            value = "";
        if (strncasecmp(value, "ramp:", 5) == 0) {
            /* the scale field holds the law's kind */
            if (gb_law_check_spec((gb_law_kind)k->scale, value) != GB_OK)
                return law_error(k->full);
            if (strlen(value) >= GB_PATH_MAX)
                return gb_error_set(GB_ECONFIG, "%s.%s: value too long", k->section, k->name);
            strcpy(field, value);
            return GB_OK;
        }
        /* a file: as a path */
        __attribute__((fallthrough));
    case T_PATH: {
        int n;
        if (value[0] == '\0' || value[0] == '/' || base == NULL || base[0] == '\0')
            n = snprintf(field, GB_PATH_MAX, "%s", value);
        else
            n = snprintf(field, GB_PATH_MAX, "%s/%s", base, value);
        if (n < 0 || n >= GB_PATH_MAX) {
            field[0] = '\0';
            return gb_error_set(GB_ECONFIG, "%s.%s: path too long", k->section, k->name);
        }
        return GB_OK;
    }
    }
    return gb_error_set(GB_ECONFIG, "%s.%s: unsupported key type", k->section, k->name);
}

typedef struct load_ctx {
    gb_params *p;
    const char *path;
    char base[GB_PATH_MAX];
    FILE *f;
    int line;         /* lines read so far (the reader counts them) */
    int failed;       /* line of the first handler failure, 0 if none */
    int too_long;     /* line that did not fit inih's buffer, 0 if none */
    int max_line;
    int nul;          /* line holding a NUL byte (not a text file), 0 if none */
    int not_utf8;     /* line that is not UTF-8 text, 0 if none (its message in utf8_msg) */
    char utf8_msg[128];
    char msg[1024];
} load_ctx;

/* inih's reader, counting lines so that handler failures know theirs and refusing
 * lines longer than inih's buffer instead of letting it split them. */
static char *load_reader(char *str, int num, void *stream)
{
    load_ctx *c = stream;
    if (c->too_long || c->nul || c->not_utf8)
        return NULL;
    const gb_ini_line got = gb_ini_read_line(c->f, str, num);
    if (got == GB_INI_END)
        return NULL;
    c->line++;
    if (got == GB_INI_NUL) {
        c->nul = c->line;
        return NULL;
    }
    if (got == GB_INI_TOO_LONG) {
        c->too_long = c->line;
        c->max_line = num - 2;
        return NULL;
    }
    if (got == GB_INI_NOT_UTF8) {
        c->not_utf8 = c->line;
        gb_ini_not_utf8_message(str, c->utf8_msg, sizeof c->utf8_msg);
        return NULL;
    }
    return str;
}

static int load_handler(void *user, const char *section, const char *name, const char *value)
{
    load_ctx *c = user;
    if (c->failed)
        return 1; /* keep inih's count; the first failure is reported */
    int rc;
    const key_def *k = find_key(section, name);
    if (k == NULL) {
        if (!section_known(section))
            rc = gb_error_set(GB_ECONFIG, "unknown section '[%s]' (key '%s')", section, name);
        else
            rc = gb_error_set(GB_ECONFIG, "unknown parameter '%s.%s'", section, name);
    } else {
        rc = apply(c->p, k, value, c->base);
    }
    if (rc != GB_OK) {
        c->failed = c->line;
        snprintf(c->msg, sizeof c->msg, "%s", gb_error_message());
        return 0;
    }
    return 1;
}

int gb_params_load(gb_params *p, const char *path)
{
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    load_ctx *c = calloc(1, sizeof *c);
    if (c == NULL) {
        fclose(f);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    c->p = p;
    c->path = path;
    c->f = f;
    const char *slash = strrchr(path, '/');
    if (slash != NULL) {
        size_t len = (size_t)(slash - path);
        if (len == 0)
            len = 1; /* "/x.ini" -> "/" */
        if (len >= sizeof c->base) {
            fclose(f);
            free(c);
            return gb_error_set(GB_ECONFIG, "cannot use '%s': path too long", path);
        }
        memcpy(c->base, path, len);
        c->base[len] = '\0';
    }
    int line = ini_parse_stream(load_reader, c, load_handler, c);
    int read_error = ferror(f);
    fclose(f);
    int rc = GB_OK;
    if (line == -2)
        rc = gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
    else if (read_error)
        rc = gb_error_set(GB_ENOINPUT, "cannot read '%s'", path);
    else if (line > 0 && (c->failed == 0 || line < c->failed))
        rc = gb_error_set(GB_ECONFIG, "%s:%d: syntax error (expected '[section]' or 'key = value')",
                          path, line);
    else if (c->failed)
        rc = gb_error_set(GB_ECONFIG, "%s:%d: %s", path, c->failed, c->msg);
    else if (c->too_long)
        rc = gb_error_set(GB_ECONFIG, "%s:%d: line longer than %d characters", path,
                          c->too_long, c->max_line);
    else if (c->nul)
        rc = gb_error_set(GB_ECONFIG, "%s:%d: not a text file (NUL byte)", path, c->nul);
    else if (c->not_utf8)
        rc = gb_error_set(GB_ECONFIG, "%s:%d: %s", path, c->not_utf8, c->utf8_msg);
    free(c);
    return rc;
}

static void trim(char *s)
{
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\n' || s[n - 1] == '\r'))
        s[--n] = '\0';
    size_t i = 0;
    while (s[i] == ' ' || s[i] == '\t')
        i++;
    if (i > 0)
        memmove(s, s + i, n - i + 1);
}

int gb_params_set(gb_params *p, const char *assignment)
{
    char buf[GB_PATH_MAX + 256];
    if (strlen(assignment) >= sizeof buf)
        return gb_error_set(GB_ECONFIG, "parameter assignment too long");
    strcpy(buf, assignment);
    char *eq = strchr(buf, '=');
    if (eq == NULL)
        return gb_error_set(GB_ECONFIG, "'%s' is not 'section.key=value'", assignment);
    *eq = '\0';
    char *key = buf, *value = eq + 1;
    trim(key);
    trim(value);
    char *dot = strchr(key, '.');
    if (dot == NULL)
        return gb_error_set(GB_ECONFIG, "unknown parameter '%s' (expected 'section.key')", key);
    *dot = '\0';
    const key_def *k = find_key(key, dot + 1);
    if (k == NULL) {
        *dot = '.';
        return gb_error_set(GB_ECONFIG, "unknown parameter '%s'", key);
    }
    return apply(p, k, value, NULL);
}

size_t gb_params_key_count(void)
{
    return NKEYS;
}

const char *gb_params_key_name(size_t i)
{
    return i < NKEYS ? keys[i].full : NULL;
}

/* %.17g of x / scale, nudged by an ulp when needed so that parsing and scaling
 * gives back exactly x. */
static void format_scaled(double x, double scale, char *tmp, size_t n)
{
    double y = x / scale;
    double cand[3] = {y, nextafter(y, INFINITY), nextafter(y, -INFINITY)};
    for (int i = 0; i < 3; i++) {
        snprintf(tmp, n, "%.17g", cand[i]);
        if (strtod(tmp, NULL) * scale == x)
            return;
    }
    snprintf(tmp, n, "%.17g", y);
}

int gb_params_format(const gb_params *p, const char *key, char *buf, size_t n)
{
    const char *dot = strchr(key, '.');
    const key_def *k = NULL;
    if (dot != NULL) {
        char section[64];
        size_t len = (size_t)(dot - key);
        if (len < sizeof section) {
            memcpy(section, key, len);
            section[len] = '\0';
            k = find_key(section, dot + 1);
        }
    }
    if (k == NULL)
        return gb_error_set(GB_ECONFIG, "unknown parameter '%s'", key);
    const char *field = (const char *)p + k->offset;
    char tmp[64] = "";
    const char *out = tmp;
    switch (k->type) {
    case T_DOUBLE:
    case T_OPTDOUBLE: {
        double x = *(const double *)field;
        if (isnan(x))
            tmp[0] = '\0';
        else
            format_scaled(x, k->scale, tmp, sizeof tmp);
        break;
    }
    case T_INT:
        snprintf(tmp, sizeof tmp, "%d", *(const int *)field);
        break;
    case T_HAND:
        out = *(const int *)field < 0 ? "left" : "right";
        break;
    case T_ROTATION:
        out = *(const int *)field < 0 ? "ccw" : "cw";
        break;
    case T_NORMAL:
        out = *(const gb_normal_force *)field == GB_NORMAL_ELASTIC ? "elastic" : "total";
        break;
    case T_INTEGRATOR:
        out = gb_integrator_name(*(const gb_integrator_kind *)field);
        break;
    case T_PATH:
    case T_LAW:
        out = field;
        break;
    }
    size_t len = strlen(out);
    if (len >= n)
        return gb_error_set(GB_EINVAL, "buffer too small for '%s'", key);
    memcpy(buf, out, len + 1);
    return GB_OK;
}

int gb_params_validate(const gb_params *p)
{
    if (p->hand != 1 && p->hand != -1)
        return gb_error_set(GB_ECONFIG, "gearbox.hand must be right or left");
    if (p->rotation != 1 && p->rotation != -1)
        return gb_error_set(GB_ECONFIG, "gearbox.rotation must be cw or ccw");
    /* every numeric key within its physical range (file units; 1e-12 of slack for the
     * unit conversions: 5 deg read as radians and back) */
    for (size_t i = 0; i < NKEYS; i++) {
        const key_def *k = &keys[i];
        const char *field = (const char *)p + k->offset;
        double v;
        if (k->type == T_INT)
            v = *(const int *)field;
        else if (k->type == T_DOUBLE || k->type == T_OPTDOUBLE)
            v = *(const double *)field / k->scale;
        else
            continue;
        if (k->type == T_OPTDOUBLE && isnan(v))
            continue;
        if (check_range(k, v, 1e-12) != GB_OK)
            return GB_ECONFIG;
    }
    if (p->mesh_constant_N_per_m == 0.0 && p->mesh_surface[0] == '\0')
        return gb_error_set(GB_ECONFIG, "no mesh stiffness: set stiffness.mesh_surface or "
                                        "stiffness.mesh_constant_N_per_m");
    if (p->normal_force != GB_NORMAL_TOTAL && p->normal_force != GB_NORMAL_ELASTIC)
        return gb_error_set(GB_ECONFIG, "friction.normal_force must be total or elastic");
    if (p->speed_ripple_Hz > 0.0 && p->speed_ripple_order > 0.0)
        return gb_error_set(GB_ECONFIG, "operation.speed_ripple_hz and speed_ripple_order are "
                                        "both set: give one");
    if (p->speed_ripple_fraction > 0.0 && !(p->speed_ripple_Hz > 0.0) &&
        !(p->speed_ripple_order > 0.0))
        return gb_error_set(GB_ECONFIG, "operation.speed_ripple_pct needs speed_ripple_hz or "
                                        "speed_ripple_order");
    if (p->speed_profile[0] != '\0' && p->speed_ripple_fraction > 0.0)
        return gb_error_set(GB_ECONFIG, "operation.speed_ripple_pct and speed_profile are both "
                                        "set: a speed law has no ripple (put it in the law's points)");
    if (memchr(p->speed_profile, '\0', GB_PATH_MAX) == NULL ||
        memchr(p->torque_profile, '\0', GB_PATH_MAX) == NULL)
        return gb_error_set(GB_ECONFIG, "operation.speed_profile or torque_profile is not a string");
    if (gb_law_check_spec(GB_LAW_SPEED, p->speed_profile) != GB_OK)
        return law_error("operation.speed_profile");
    if (gb_law_check_spec(GB_LAW_TORQUE, p->torque_profile) != GB_OK)
        return law_error("operation.torque_profile");
    if (p->integrator != GB_INTEGRATOR_CVODE && p->integrator != GB_INTEGRATOR_RK4 &&
        p->integrator != GB_INTEGRATOR_RADAU5)
        return gb_error_set(GB_ECONFIG, "simulation.integrator must be cvode, radau5 or rk4");
    /* Untrusted sizes: the recording holds 13 channels of this many doubles. */
    double samples = (p->settle_s + p->duration_s) * p->sample_rate_Hz;
    if (samples > 2e8)
        return gb_error_set(GB_ECONFIG, "simulation: (settle_s + duration_s) * sample_rate_Hz = "
                                        "%.3g samples is more than 2e8", samples);
    if (p->duration_s * p->sample_rate_Hz < 2.0)
        return gb_error_set(GB_ECONFIG, "simulation.duration_s gives fewer than 2 samples at "
                                        "%g Hz", p->sample_rate_Hz);
    return GB_OK;
}

size_t gb_params_warnings(const gb_params *p, char *buf, size_t n)
{
    size_t count = 0;
    if (buf != NULL && n > 0)
        buf[0] = '\0';
    if (!isnan(p->lead_angle_rad) && p->worm_radius_m > 0 && p->gear_radius_m > 0 &&
        p->gear_teeth > 0) {
        double derived = gb_worm_lead_angle(p->worm_starts, p->gear_teeth, p->worm_radius_m,
                                            p->gear_radius_m);
        double rel = fabs(p->lead_angle_rad - derived) / derived;
        if (rel > 1e-3) {
            count++;
            if (buf != NULL && n > 0) {
                size_t len = strlen(buf);
                snprintf(buf + len, n - len,
                         "gearbox.lead_angle_deg = %.6g differs by %.2g %% from the %.6g deg "
                         "the radii and tooth counts give (tan lambda = Z_w R_g / (Z_g R_w)); "
                         "the model uses %.6g deg\n",
                         p->lead_angle_rad / DEG, rel * 100.0, derived / DEG, derived / DEG);
            }
        }
    }
    return count;
}

int gb_params_default_path(char *buf, size_t n)
{
    const char *env = getenv("GEARBENCH_PARAMS");
    if (env != NULL && env[0] != '\0') {
        if (access(env, R_OK) != 0)
            return gb_error_set(GB_ENOINPUT, "cannot open '%s' (GEARBENCH_PARAMS): %s", env,
                                strerror(errno));
        if (strlen(env) >= n)
            return gb_error_set(GB_EINVAL, "buffer too small for '%s'", env);
        strcpy(buf, env);
        return GB_OK;
    }
    if (gb_data_path("worm-gear.ini", buf, n) != GB_OK)
        return gb_error_code() == GB_ENOINPUT
                   ? gb_error_prefix("cannot find the default parameter file (use --params "
                                     "FILE or set GEARBENCH_PARAMS): ")
                   : gb_error_code();
    return GB_OK;
}

int gb_integrator_parse(const char *name, gb_integrator_kind *kind)
{
    static const gb_integrator_kind kinds[3] = { GB_INTEGRATOR_CVODE, GB_INTEGRATOR_RK4,
                                                 GB_INTEGRATOR_RADAU5 };
    for (int i = 0; name != NULL && i < 3; i++) {
        if (strcasecmp(name, gb_integrator_name(kinds[i])) == 0) {
            *kind = kinds[i];
            return GB_OK;
        }
    }
    return gb_error_set(GB_ECONFIG, "'%s' is not an integrator: cvode, radau5 or rk4",
                        name != NULL ? name : "(null)");
}

const char *gb_integrator_name(gb_integrator_kind k)
{
    switch (k) {
    case GB_INTEGRATOR_CVODE:
        return "cvode";
    case GB_INTEGRATOR_RK4:
        return "rk4";
    case GB_INTEGRATOR_RADAU5:
        return "radau5";
    }
    return "?";
}
