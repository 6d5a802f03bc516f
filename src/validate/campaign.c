/* The campaign file (docs/validate.md): which bench recordings, which model parameters,
 * which channels to pair, which tolerances. Parsed with libinih through a line-counting
 * reader so that every key keeps its line and every message reads "FILE:LINE: ...". */
#include "common/ini_line.h"
#include "gearbench/validate.h"
#include "gearbench/bench.h"
#include "gearbench/error.h"

#include <errno.h>
#include <stdarg.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

void gb_tolerances_init(gb_tolerances *tol)
{
    if (tol == NULL)
        return;
    tol->te_correlation_min = 0.8;
    tol->te_nrmse_max = 0.2;
    tol->channel_correlation_min = NAN;
    tol->channel_nrmse_max = NAN;
    tol->trend_agreement_min = 0.5;
    tol->normalized_difference_max = 0.4;
    tol->te_magnitude_ratio_max = 2.0;
    tol->torque_deviation_max = 0.05;
    tol->torque_deviation_floor_Nm = 0.2;
    tol->channel_magnitude_ratio_max = NAN;
    tol->runup_correlation_min = 0.9;
    tol->runup_peak_speed_max = 0.05;
    tol->runup_peak_ratio_max = 2.0;
}

/* the tolerance keys, in gb_tolerances field order */
#define N_TOL 12
static const char *const tol_keys[N_TOL] = {
    "te_correlation_min", "te_nrmse_max", "channel_correlation_min", "channel_nrmse_max",
    "trend_agreement_min", "normalized_difference_max", "te_magnitude_ratio_max",
    "torque_deviation_max", "torque_deviation_floor_Nm", "runup_correlation_min",
    "runup_peak_speed_max", "runup_peak_ratio_max"};

static double *tol_field(gb_tolerances *t, size_t i)
{
    double *f[N_TOL] = {&t->te_correlation_min, &t->te_nrmse_max, &t->channel_correlation_min,
                        &t->channel_nrmse_max, &t->trend_agreement_min,
                        &t->normalized_difference_max, &t->te_magnitude_ratio_max,
                        &t->torque_deviation_max, &t->torque_deviation_floor_Nm,
                        &t->runup_correlation_min, &t->runup_peak_speed_max,
                        &t->runup_peak_ratio_max};
    return f[i];
}

/* The channels gb_simulate records that a pair may name (docs/model.md). */
static const char *const model_channels[] = {
    "bearing_worm_x", "bearing_worm_y", "bearing_worm_z", "bearing_gear_x", "bearing_gear_y",
    "bearing_gear_z", "theta_worm", "theta_gear", "te", "mesh_force", "torque_worm"};
#define N_MODEL_CHANNELS (sizeof model_channels / sizeof model_channels[0])

/* [campaign] keys */
enum {
    K_NAME, K_DESCRIPTION, K_PARAMS, K_TACH_WORM, K_TACH_GEAR, K_WORM_PPR, K_GEAR_PPR, K_SPR,
    K_TAPE_CAL, K_GEAR_TAPE, K_SIM_DURATION, K_PULSES, K_REPAIR_PULSES, K_THRESHOLD,
    K_HYSTERESIS, K_EDGES, K_TOLERANCE, K_PPR_OVERRIDE, K_RUNUP_ORDERS, K_LINE_HZ, N_CKEYS
};
static const char *const campaign_keys[N_CKEYS] = {
    "name", "description", "params", "tach_worm", "tach_gear", "worm_ppr", "gear_ppr",
    "samples_per_rev", "tape_calibration", "gear_tape_correction", "sim_duration_s", "pulses",
    "repair_pulses", "threshold", "hysteresis", "edges", "tolerance", "ppr_override",
    "runup_orders", "line_frequency_hz"};

static const char *const test_keys[] = {"recording", "worm_speed_rpm", "gear_torque_Nm", "from_s",
                                        "to_s", "kind", "speed_profile"};
#define N_TKEYS (sizeof test_keys / sizeof test_keys[0])

/* edit distance of two short keys (SIZE_MAX when too long to matter) */
static size_t edit_distance(const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b), row[64];
    if (na > 63 || nb > 63)
        return (size_t)-1;
    for (size_t j = 0; j <= nb; j++)
        row[j] = j;
    for (size_t i = 1; i <= na; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= nb; j++) {
            size_t up = row[j], best = diag + (a[i - 1] != b[j - 1]);
            if (row[j - 1] + 1 < best)
                best = row[j - 1] + 1;
            if (up + 1 < best)
                best = up + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[nb];
}

/* ": did you mean 'KEY'?" for the nearest of keys[n] (within a third of the length,
 * at least 2 edits, or one a prefix of the other), else "" */
static void did_you_mean(const char *word, const char *const *keys, size_t n, char *out, size_t cap)
{
    const char *best = NULL;
    size_t best_d = (size_t)-1, len = strlen(word), limit = len / 3 > 2 ? len / 3 : 2;
    for (size_t i = 0; i < n; i++) {
        size_t d = edit_distance(word, keys[i]), lk = strlen(keys[i]);
        size_t shorter = len < lk ? len : lk;
        if (shorter >= 3 && strncmp(word, keys[i], shorter) == 0 && d > limit)
            d = limit;
        if (d <= limit && d < best_d) {
            best = keys[i];
            best_d = d;
        }
    }
    if (best != NULL)
        snprintf(out, cap, ": did you mean '%s'?", best);
    else if (cap > 0)
        out[0] = '\0';
}

typedef struct parse_ctx {
    gb_campaign *c;
    const char *path;
    FILE *f;
    int line;                 /* lines read so far */
    int failed;               /* line of the first failure, 0 if none */
    int failed_code;
    char msg[1024];
    int ckey_line[N_CKEYS];
    char *raw_params, *raw_tape;
    size_t cap_tests, cap_pairs;
    int campaign_line, tolerances_line, pairs_line, report_line;
    int spectra_line;         /* [report] spectra, 0 when not given */
    int in_test;              /* the reader's current section is a test section */
    struct housing_entry { char *bench, *file; int line; } *housing;   /* [housing], file order */
    size_t n_housing, cap_housing;
} parse_ctx;

static int fail_at(parse_ctx *p, int line, int code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int fail_at(parse_ctx *p, int line, int code, const char *fmt, ...)
{
    if (p->failed)
        return 0;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->msg, sizeof p->msg, fmt, ap);
    va_end(ap);
    p->failed = line;
    p->failed_code = code;
    return 0;
}

static int oom(parse_ctx *p)
{
    return fail_at(p, p->line, GB_ENOMEM, "out of memory");
}

static const char *skip_space(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* "test NAME" -> NAME (trimmed), or NULL when the section is not a test section */
static int test_section_name(const char *section, char *out, size_t cap)
{
    if (strncmp(section, "test", 4) != 0 || (section[4] != ' ' && section[4] != '\t'))
        return 0;
    const char *s = skip_space(section + 4);
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t'))
        n--;
    if (n >= cap)
        n = cap - 1;
    memcpy(out, s, n);
    out[n] = '\0';
    return 1;
}

static gb_campaign_test *find_test(gb_campaign *c, const char *name)
{
    for (size_t i = 0; i < c->n_tests; i++)
        if (strcmp(c->tests[i].name, name) == 0)
            return &c->tests[i];
    for (size_t i = 0; i < c->n_runups; i++)
        if (strcmp(c->runups[i].name, name) == 0)
            return &c->runups[i];
    return NULL;
}

/* keep the tests of t[*n] named in names[n_names], in order */
static void keep_named(gb_campaign_test *t, size_t *n, const char *const *names, size_t n_names)
{
    size_t k = 0;
    for (size_t i = 0; i < *n; i++) {
        int keep = 0;
        for (size_t j = 0; j < n_names; j++)
            keep |= strcmp(t[i].name, names[j]) == 0;
        if (keep) {
            t[k++] = t[i];
        } else {
            free(t[i].name);
            free(t[i].recording);
            free(t[i].speed_profile);
        }
    }
    *n = k;
}

/* A section header, seen by the reader before inih: tests are registered here so
 * that a test section without keys is still known, and a repeated one refused. */
static void section_header(parse_ctx *p, const char *line)
{
    const char *s = skip_space(line);
    if (*s != '[')
        return;
    const char *end = strchr(s, ']');
    if (end == NULL)
        return; /* inih reports the syntax error */
    char sec[256];
    size_t n = (size_t)(end - s - 1);
    if (n >= sizeof sec)
        n = sizeof sec - 1;
    memcpy(sec, s + 1, n);
    sec[n] = '\0';
    /* inih trims the section name; so do we */
    char *t = sec;
    while (*t == ' ' || *t == '\t')
        t++;
    size_t len = strlen(t);
    while (len > 0 && (t[len - 1] == ' ' || t[len - 1] == '\t'))
        t[--len] = '\0';
    gb_campaign *c = p->c;
    char name[256];
    p->in_test = 0;
    if (strcmp(t, "test") == 0) {
        fail_at(p, p->line, GB_ECONFIG, "test section '[%s]' has no name (write [test NAME])", t);
        return;
    }
    if (test_section_name(t, name, sizeof name)) {
        p->in_test = 1;
        if (name[0] == '\0') {
            fail_at(p, p->line, GB_ECONFIG, "test section '[%s]' has no name (write [test NAME])", t);
            return;
        }
        gb_campaign_test *old = find_test(c, name);
        if (old != NULL) {
            fail_at(p, p->line, GB_ECONFIG, "test '%s' is defined twice (first on line %d)", name,
                    old->line);
            return;
        }
        if (c->n_tests == p->cap_tests) {
            size_t cap = p->cap_tests ? 2 * p->cap_tests : 16;
            gb_campaign_test *nt = realloc(c->tests, cap * sizeof *nt);
            if (nt == NULL) {
                oom(p);
                return;
            }
            c->tests = nt;
            p->cap_tests = cap;
        }
        gb_campaign_test *tt = &c->tests[c->n_tests];
        memset(tt, 0, sizeof *tt);
        tt->worm_speed_rpm = NAN;
        tt->gear_torque_Nm = NAN;
        tt->from_s = 0.0;
        tt->to_s = INFINITY;
        tt->speed_ripple_pct = tt->speed_ripple_order = NAN;
        tt->line = p->line;
        tt->name = strdup(name);
        if (tt->name == NULL) {
            oom(p);
            return;
        }
        c->n_tests++;
        return;
    }
    int *seen = NULL;
    if (strcmp(t, "campaign") == 0)
        seen = &p->campaign_line;
    else if (strcmp(t, "tolerances") == 0)
        seen = &p->tolerances_line;
    else if (strcmp(t, "pairs") == 0)
        seen = &p->pairs_line;
    else if (strcmp(t, "report") == 0)
        seen = &p->report_line;
    else if (strcmp(t, "housing") == 0)
        seen = &c->housing_section_line;
    else {
        fail_at(p, p->line, GB_ECONFIG,
                "unknown section '[%s]' (expected [campaign], [tolerances], [pairs], [housing], [report] "
                "or [test NAME])", t);
        return;
    }
    if (*seen) {
        fail_at(p, p->line, GB_ECONFIG, "section '[%s]' appears twice (first on line %d)", t, *seen);
        return;
    }
    *seen = p->line;
}

/* inih's reader: counts lines, sees section headers, refuses lines longer than inih's
 * buffer instead of letting it split them. */
static char *reader(char *str, int num, void *stream)
{
    parse_ctx *p = stream;
    if (p->failed)
        return NULL; /* stop at the first failure */
    const gb_ini_line got = gb_ini_read_line(p->f, str, num);
    if (got == GB_INI_END)
        return NULL;
    p->line++;
    if (got == GB_INI_NUL) {
        fail_at(p, p->line, GB_ECONFIG, "not a text file (NUL byte)");
        return NULL;
    }
    if (got == GB_INI_TOO_LONG) {
        fail_at(p, p->line, GB_ECONFIG, "line longer than %d characters", num - 2);
        return NULL;
    }
    if (got == GB_INI_NOT_UTF8) {
        char msg[128];
        gb_ini_not_utf8_message(str, msg, sizeof msg);
        fail_at(p, p->line, GB_ECONFIG, "%s", msg);
        return NULL;
    }
    const char *s = str;
    if (p->line == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
        (unsigned char)s[2] == 0xBF)
        s += 3;
    section_header(p, s);
    return p->failed ? NULL : str;
}

static int parse_number(const char *v, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(v, &end);
    if (v[0] == '\0' || *end != '\0' || errno != 0 || !isfinite(d))
        return 0;
    *out = d;
    return 1;
}

static int parse_int(const char *v, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long d = strtol(v, &end, 10);
    if (v[0] == '\0' || *end != '\0' || errno != 0 || d < lo || d > hi)
        return 0;
    *out = d;
    return 1;
}

static int parse_bool(const char *v, int *out)
{
    if (!strcasecmp(v, "yes") || !strcasecmp(v, "true") || !strcasecmp(v, "on") || !strcmp(v, "1")) {
        *out = 1;
        return 1;
    }
    if (!strcasecmp(v, "no") || !strcasecmp(v, "false") || !strcasecmp(v, "off") || !strcmp(v, "0")) {
        *out = 0;
        return 1;
    }
    return 0;
}

static int set_string(parse_ctx *p, char **dst, const char *v)
{
    char *s = strdup(v);
    if (s == NULL)
        return oom(p);
    free(*dst);
    *dst = s;
    return 1;
}

/* runup_orders = 1x,2x: multiples of the mesh order Z_w, each in (0, 64], distinct,
 * at most 8 ("x" optional) */
static int runup_orders_key(parse_ctx *p, const char *v)
{
    gb_campaign *c = p->c;
    const size_t cap = sizeof c->runup_orders / sizeof c->runup_orders[0];
    char buf[256];
    if (strlen(v) >= sizeof buf)
        return fail_at(p, p->line, GB_ECONFIG, "runup_orders: too long");
    snprintf(buf, sizeof buf, "%s", v);
    size_t n = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok != NULL;
         tok = strtok_r(NULL, ",", &save)) {
        tok = (char *)skip_space(tok);
        size_t len = strlen(tok);
        while (len > 0 && (tok[len - 1] == ' ' || tok[len - 1] == '\t'))
            tok[--len] = '\0';
        if (len > 0 && (tok[len - 1] == 'x' || tok[len - 1] == 'X'))
            tok[--len] = '\0';
        double d;
        if (!parse_number(tok, &d) || !(d > 0.0) || d > 64.0)
            return fail_at(p, p->line, GB_ECONFIG, "runup_orders: '%s' is not a list of multiples "
                           "of the mesh order in (0, 64] (e.g. 1x,2x)", v);
        for (size_t i = 0; i < n; i++)
            if (c->runup_orders[i] == d)
                return fail_at(p, p->line, GB_ECONFIG, "runup_orders: %gx is given twice", d);
        if (n == cap)
            return fail_at(p, p->line, GB_ECONFIG, "runup_orders: more than %zu orders", cap);
        c->runup_orders[n++] = d;
    }
    if (n == 0)
        return fail_at(p, p->line, GB_ECONFIG, "runup_orders: empty (e.g. 1x,2x)");
    c->n_runup_orders = n;
    c->runup_orders_line = p->line;
    return 1;
}

static int campaign_key(parse_ctx *p, const char *name, const char *v)
{
    gb_campaign *c = p->c;
    int k = -1;
    for (int i = 0; i < N_CKEYS; i++)
        if (strcmp(name, campaign_keys[i]) == 0)
            k = i;
    if (k < 0) {
        char hint[96];
        did_you_mean(name, campaign_keys, N_CKEYS, hint, sizeof hint);
        return fail_at(p, p->line, GB_ECONFIG,
                       "unknown key '%s' in [campaign]%s (known: name, description, params, tach_worm, "
                       "tach_gear, worm_ppr, gear_ppr, samples_per_rev, tape_calibration, "
                       "gear_tape_correction, sim_duration_s, pulses, repair_pulses, threshold, "
                       "hysteresis, edges, tolerance, ppr_override, runup_orders, line_frequency_hz)",
                       name, hint);
    }
    if (p->ckey_line[k])
        return fail_at(p, p->line, GB_ECONFIG, "key '%s' is given twice (first on line %d)", name,
                       p->ckey_line[k]);
    p->ckey_line[k] = p->line;
    long l;
    double d;
    switch (k) {
    case K_NAME:
        if (v[0] == '\0')
            return fail_at(p, p->line, GB_ECONFIG, "name: empty value");
        return set_string(p, &c->name, v);
    case K_DESCRIPTION:
        return set_string(p, &c->description, v);
    case K_PARAMS:
        if (v[0] == '\0')
            return fail_at(p, p->line, GB_ECONFIG, "params: empty path");
        return set_string(p, &p->raw_params, v);
    case K_TACH_WORM:
    case K_TACH_GEAR:
        if (v[0] == '\0')
            return fail_at(p, p->line, GB_ECONFIG, "%s: empty channel name", name);
        if (k == K_TACH_WORM)
            c->tach_worm_line = p->line;
        else
            c->tach_gear_line = p->line;
        return set_string(p, k == K_TACH_WORM ? &c->tach_worm : &c->tach_gear, v);
    case K_WORM_PPR:
    case K_GEAR_PPR:
        if (!parse_int(v, 1, 1000000, &l))
            return fail_at(p, p->line, GB_ECONFIG, "%s: '%s' is not an integer in [1, 1000000]",
                           name, v);
        *(k == K_WORM_PPR ? &c->worm_ppr : &c->gear_ppr) = (int)l;
        *(k == K_WORM_PPR ? &c->worm_ppr_line : &c->gear_ppr_line) = p->line;
        return 1;
    case K_SPR:
        if (!parse_int(v, 16, 65536, &l) || l % 2 != 0)
            return fail_at(p, p->line, GB_ECONFIG,
                           "samples_per_rev: '%s' is not an even integer in [16, 65536]", v);
        c->samples_per_rev = (size_t)l;
        return 1;
    case K_TAPE_CAL:
        if (v[0] == '\0')
            return fail_at(p, p->line, GB_ECONFIG, "tape_calibration: empty path");
        c->tape_calibration_line = p->line;
        return set_string(p, &p->raw_tape, v);
    case K_GEAR_TAPE:
        if (!parse_bool(v, &c->gear_tape_correction))
            return fail_at(p, p->line, GB_ECONFIG, "gear_tape_correction: '%s' is not yes or no", v);
        return 1;
    case K_SIM_DURATION:
        if (!parse_number(v, &d) || !(d > 0.0) || d > 3600.0)
            return fail_at(p, p->line, GB_ECONFIG,
                           "sim_duration_s: '%s' is not a number of seconds in (0, 3600]", v);
        c->sim_duration_s = d;
        return 1;
    case K_REPAIR_PULSES: {
        int yes;
        if (p->ckey_line[K_PULSES])
            return fail_at(p, p->line, GB_ECONFIG, "repair_pulses and pulses (line %d) say the same: "
                           "give one", p->ckey_line[K_PULSES]);
        if (!parse_bool(v, &yes))
            return fail_at(p, p->line, GB_ECONFIG, "repair_pulses: '%s' is not yes or no", v);
        c->pulses = yes ? GB_PULSES_REPAIR : GB_PULSES_REFUSE;
        return 1;
    }
    case K_THRESHOLD:
        if (!parse_number(v, &d))
            return fail_at(p, p->line, GB_ECONFIG, "threshold: '%s' is not a number (the edge level "
                           "in the tach channels' unit)", v);
        c->threshold = d;
        return 1;
    case K_HYSTERESIS:
        if (!parse_number(v, &d) || d < 0.0 || d >= 0.5)
            return fail_at(p, p->line, GB_ECONFIG, "hysteresis: '%s' is not a fraction in [0, 0.5)", v);
        c->hysteresis = d;
        return 1;
    case K_EDGES:
        if (strcmp(v, "rising") == 0)
            c->falling = 0;
        else if (strcmp(v, "falling") == 0)
            c->falling = 1;
        else
            return fail_at(p, p->line, GB_ECONFIG, "edges: '%s' is not rising or falling", v);
        return 1;
    case K_TOLERANCE:
        if (!parse_number(v, &d) || !(d > 0.0 && d < 0.5))
            return fail_at(p, p->line, GB_ECONFIG, "tolerance: '%s' is not a fraction in (0, 0.5)", v);
        c->tolerance = d;
        return 1;
    case K_RUNUP_ORDERS:
        return runup_orders_key(p, v);
    case K_LINE_HZ:
        if (strcasecmp(v, "none") == 0) {
            c->line_frequency_hz = NAN;
        } else if (!parse_number(v, &d) || !(d >= 1.0 && d <= 1000.0)) {
            return fail_at(p, p->line, GB_ECONFIG, "line_frequency_hz: '%s' is not 'none' or a "
                           "frequency in [1, 1000] Hz (50 or 60)", v);
        } else {
            c->line_frequency_hz = d;
        }
        c->line_frequency_line = p->line;
        return 1;
    case K_PPR_OVERRIDE:
        if (!parse_bool(v, &c->ppr_override))
            return fail_at(p, p->line, GB_ECONFIG, "ppr_override: '%s' is not yes or no", v);
        return 1;
    case K_PULSES:
        if (p->ckey_line[K_REPAIR_PULSES])
            return fail_at(p, p->line, GB_ECONFIG, "pulses and repair_pulses (line %d) say the same: "
                           "give one", p->ckey_line[K_REPAIR_PULSES]);
        if (strcmp(v, "repair") == 0)
            c->pulses = GB_PULSES_REPAIR;
        else if (strcmp(v, "refuse") == 0)
            c->pulses = GB_PULSES_REFUSE;
        else
            return fail_at(p, p->line, GB_ECONFIG, "pulses: '%s' is not repair or refuse", v);
        return 1;
    }
    return 1;
}

/* ---- [housing]: the measured path from a model force to a bench channel ------------- */

/* [tolerances] channel_magnitude_ratio_max: judges the pairs with an FRF */
static int housing_tolerance_key(parse_ctx *p, const char *name, const char *v)
{
    gb_campaign *c = p->c;
    if (c->channel_magnitude_ratio_line)
        return fail_at(p, p->line, GB_ECONFIG, "tolerance '%s' is given twice (first on line %d)",
                       name, c->channel_magnitude_ratio_line);
    c->channel_magnitude_ratio_line = p->line;
    double d;
    if (strcasecmp(v, "none") == 0) {
        c->tol.channel_magnitude_ratio_max = NAN;
        return 1;
    }
    if (!parse_number(v, &d) || d < 1.0 || d > 1e6)
        return fail_at(p, p->line, GB_ECONFIG, "%s: '%s' is not 'none' or a number in [1, 1e6]", name, v);
    c->tol.channel_magnitude_ratio_max = d;
    return 1;
}

/* BENCH_CHANNEL = FRF file: kept until the whole file is read ([pairs] may follow) */
static int housing_key(parse_ctx *p, const char *name, const char *v)
{
    for (size_t i = 0; i < p->n_housing; i++)
        if (strcmp(p->housing[i].bench, name) == 0)
            return fail_at(p, p->line, GB_ECONFIG, "[housing] '%s' is given twice (first on line %d)",
                           name, p->housing[i].line);
    if (v[0] == '\0')
        return fail_at(p, p->line, GB_ECONFIG, "[housing] '%s': empty path (the FRF file, e.g. "
                       "housing/%s.csv)", name, name);
    if (p->n_housing == p->cap_housing) {
        size_t cap = p->cap_housing ? 2 * p->cap_housing : 8;
        struct housing_entry *h = realloc(p->housing, cap * sizeof *h);
        if (h == NULL)
            return oom(p);
        p->housing = h;
        p->cap_housing = cap;
    }
    struct housing_entry *e = &p->housing[p->n_housing];
    e->bench = strdup(name);
    e->file = strdup(v);
    e->line = p->line;
    if (e->bench == NULL || e->file == NULL) {
        free(e->bench);
        free(e->file);
        return oom(p);
    }
    p->n_housing++;
    return 1;
}

static void housing_free(parse_ctx *p)
{
    for (size_t i = 0; i < p->n_housing; i++) {
        free(p->housing[i].bench);
        free(p->housing[i].file);
    }
    free(p->housing);
}

static char *resolve(const char *dir, const char *rel);

/* every [housing] key names a pair's bench channel; its FRF is read now */
static int housing_finish(parse_ctx *p, const char *dir)
{
    gb_campaign *c = p->c;
    for (size_t i = 0; i < p->n_housing; i++) {
        const struct housing_entry *e = &p->housing[i];
        gb_campaign_pair *pp = NULL;
        for (size_t k = 0; k < c->n_pairs && pp == NULL; k++)
            if (strcmp(c->pairs[k].bench, e->bench) == 0)
                pp = &c->pairs[k];
        if (pp == NULL) {
            char list[512] = "";
            size_t used = 0;
            for (size_t k = 0; k < c->n_pairs && used + 1 < sizeof list; k++)
                used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "",
                                         c->pairs[k].bench);
            return gb_error_set(GB_ECONFIG, "%s:%d: [housing] '%s' is not a bench channel of [pairs] "
                                "(they are: %s)", p->path, e->line, e->bench, list);
        }
        if ((pp->housing = resolve(dir, e->file)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        pp->housing_line = e->line;
        pp->frf = gb_housing_frf_load(pp->housing);
        if (pp->frf == NULL)
            return gb_error_prefix("%s:%d: [housing] '%s': ", p->path, e->line, e->bench);
    }
    return GB_OK;
}

static int tolerance_key(parse_ctx *p, const char *name, const char *v)
{
    gb_campaign *c = p->c;
    for (size_t i = 0; i < N_TOL; i++) {
        if (strcmp(name, tol_keys[i]) != 0)
            continue;
        int *tl = i < 9 ? &c->tolerance_line[i] : &c->runup_tolerance_line[i - 9];
        if (*tl)
            return fail_at(p, p->line, GB_ECONFIG, "tolerance '%s' is given twice (first on line %d)",
                           name, *tl);
        *tl = p->line;
        double d;
        if (strcasecmp(v, "none") == 0) {
            *tol_field(&c->tol, i) = NAN;
            return 1;
        }
        /* correlations live in [-1, 1], the agreement and the torque fraction in [0, 1],
         * a ratio of magnitudes is >= 1, the others are non-negative */
        int is_corr = (i == 0 || i == 2 || i == 9);
        double lo = is_corr ? -1.0 : (i == 6 || i == 11 ? 1.0 : 0.0);
        double hi = is_corr ? 1.0 : (i == 4 || i == 7 ? 1.0 : i == 10 ? 10.0 : 1e6);
        if (!parse_number(v, &d) || d < lo || d > hi)
            return fail_at(p, p->line, GB_ECONFIG, "%s: '%s' is not 'none' or a number in [%g, %g]",
                           name, v, lo, hi);
        *tol_field(&c->tol, i) = d;
        return 1;
    }
    if (strcmp(name, "channel_magnitude_ratio_max") == 0)
        return housing_tolerance_key(p, name, v);
    char hint[96];
    did_you_mean(name, tol_keys, N_TOL, hint, sizeof hint);
    return fail_at(p, p->line, GB_ECONFIG,
                   "unknown tolerance '%s'%s (known: te_correlation_min, te_nrmse_max, "
                   "channel_correlation_min, channel_nrmse_max, trend_agreement_min, "
                   "normalized_difference_max, te_magnitude_ratio_max, torque_deviation_max, "
                   "torque_deviation_floor_Nm, channel_magnitude_ratio_max, runup_correlation_min, "
                   "runup_peak_speed_max, runup_peak_ratio_max)", name, hint);
}

static int pair_key(parse_ctx *p, const char *name, const char *v)
{
    gb_campaign *c = p->c;
    for (size_t i = 0; i < c->n_pairs; i++)
        if (strcmp(c->pairs[i].bench, name) == 0)
            return fail_at(p, p->line, GB_ECONFIG, "bench channel '%s' is paired twice (first on line %d)",
                           name, c->pairs[i].line);
    int known = 0;
    for (size_t i = 0; i < N_MODEL_CHANNELS; i++)
        known |= strcmp(v, model_channels[i]) == 0;
    if (!known)
        return fail_at(p, p->line, GB_ECONFIG,
                       "pair '%s = %s': the model has no channel '%s' (it records bearing_worm_x|y|z, "
                       "bearing_gear_x|y|z, theta_worm, theta_gear, te, mesh_force, torque_worm)",
                       name, v, v);
    if (c->n_pairs == p->cap_pairs) {
        size_t cap = p->cap_pairs ? 2 * p->cap_pairs : 8;
        gb_campaign_pair *np = realloc(c->pairs, cap * sizeof *np);
        if (np == NULL)
            return oom(p);
        c->pairs = np;
        p->cap_pairs = cap;
    }
    gb_campaign_pair *pp = &c->pairs[c->n_pairs];
    memset(pp, 0, sizeof *pp);
    pp->line = p->line;
    pp->body = -1;
    pp->bench = strdup(name);
    pp->model = strdup(v);
    if (pp->bench == NULL || pp->model == NULL) {
        free(pp->bench);
        free(pp->model);
        return oom(p);
    }
    /* bearing_worm_x -> body 0, 'x' */
    if (strncmp(v, "bearing_", 8) == 0 && strlen(v) == 14) {
        pp->body = strncmp(v + 8, "worm", 4) == 0 ? 0 : 1;
        pp->direction = v[13];
    }
    c->n_pairs++;
    return 1;
}

/* [test NAME] speed_ripple_pct / speed_ripple_order: the bench motor's ripple at this
 * test, which its model is given (docs/validate.md); 0 when not one of them */
static int test_ripple_key(parse_ctx *p, gb_campaign_test *t, const char *name, const char *v, int *rc)
{
    int pct = strcmp(name, "speed_ripple_pct") == 0;
    if (!pct && strcmp(name, "speed_ripple_order") != 0)
        return 0;
    int *line = pct ? &t->ripple_line : &t->ripple_order_line;
    double d;
    if (*line)
        *rc = fail_at(p, p->line, GB_ECONFIG, "test '%s': %s is given twice (first on line %d)", t->name,
                      name, *line);
    else if (!parse_number(v, &d) || (pct ? !(d >= 0.0 && d <= 50.0) : !(d > 0.0 && d <= 1e4)))
        *rc = fail_at(p, p->line, GB_ECONFIG, "test '%s': %s: '%s' is not %s", t->name, name, v,
                      pct ? "a peak percentage of the speed in [0, 50]" : "a worm order in (0, 1e4]");
    else {
        *line = p->line;
        *(pct ? &t->speed_ripple_pct : &t->speed_ripple_order) = d;
        *rc = 1;
    }
    return 1;
}

static int test_key(parse_ctx *p, const char *tname, const char *name, const char *v)
{
    gb_campaign_test *t = find_test(p->c, tname);
    if (t == NULL)
        return fail_at(p, p->line, GB_ECONFIG, "internal: test '%s' not registered", tname);
    int ripple_rc;
    if (test_ripple_key(p, t, name, v, &ripple_rc))
        return ripple_rc;
    double d;
    if (strcmp(name, "recording") == 0) {
        if (t->recording_line)
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': recording is given twice (first on line %d)",
                           tname, t->recording_line);
        if (v[0] == '\0')
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': recording: empty path", tname);
        t->recording_line = p->line;
        return set_string(p, &t->recording, v);
    }
    if (strcmp(name, "worm_speed_rpm") == 0) {
        if (t->speed_line)
            return fail_at(p, p->line, GB_ECONFIG,
                           "test '%s': worm_speed_rpm is given twice (first on line %d)", tname,
                           t->speed_line);
        if (!parse_number(v, &d) || !(d > 0.0) || d > 1e6)
            return fail_at(p, p->line, GB_ECONFIG,
                           "test '%s': worm_speed_rpm: '%s' is not a speed in (0, 1e6] rpm", tname, v);
        t->speed_line = p->line;
        t->worm_speed_rpm = d;
        return 1;
    }
    if (strcmp(name, "gear_torque_Nm") == 0) {
        if (t->torque_line)
            return fail_at(p, p->line, GB_ECONFIG,
                           "test '%s': gear_torque_Nm is given twice (first on line %d)", tname,
                           t->torque_line);
        if (!parse_number(v, &d) || d < 0.0 || d > 1e7)
            return fail_at(p, p->line, GB_ECONFIG,
                           "test '%s': gear_torque_Nm: '%s' is not a torque in [0, 1e7] N m", tname, v);
        t->torque_line = p->line;
        t->gear_torque_Nm = d;
        return 1;
    }
    if (strcmp(name, "from_s") == 0 || strcmp(name, "to_s") == 0) {
        int from = name[0] == 'f';
        int *line = from ? &t->from_line : &t->to_line;
        if (*line)
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': %s is given twice (first on line %d)",
                           tname, name, *line);
        if (!parse_number(v, &d) || d < 0.0 || d > 1e9)
            return fail_at(p, p->line, GB_ECONFIG,
                           "test '%s': %s: '%s' is not a time in [0, 1e9] s from the recording's "
                           "first sample", tname, name, v);
        *line = p->line;
        *(from ? &t->from_s : &t->to_s) = d;
        return 1;
    }
    if (strcmp(name, "kind") == 0) {
        if (t->kind_line)
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': kind is given twice (first on line %d)",
                           tname, t->kind_line);
        t->kind_line = p->line;
        if (strcmp(v, "runup") == 0)
            t->runup = 1;
        else if (strcmp(v, "steady") == 0)
            t->runup = 0;
        else
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': kind: '%s' is not steady or runup",
                           tname, v);
        return 1;
    }
    if (strcmp(name, "speed_profile") == 0) {
        if (t->speed_profile_line)
            return fail_at(p, p->line, GB_ECONFIG,
                           "test '%s': speed_profile is given twice (first on line %d)", tname,
                           t->speed_profile_line);
        if (v[0] == '\0')
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': speed_profile: empty (give tach, "
                           "ramp:RPM0:RPM1:SECONDS or a CSV file)", tname);
        t->speed_profile_line = p->line;
        if (strcmp(v, "tach") == 0)
            return 1;
        if (gb_law_check_spec(GB_LAW_SPEED, v) != GB_OK) {
            char msg[512];
            snprintf(msg, sizeof msg, "%s", gb_error_message());
            gb_error_clear();
            return fail_at(p, p->line, GB_ECONFIG, "test '%s': speed_profile: %s", tname, msg);
        }
        return set_string(p, &t->speed_profile, v);
    }
    char hint[96];
    did_you_mean(name, test_keys, N_TKEYS, hint, sizeof hint);
    return fail_at(p, p->line, GB_ECONFIG,
                   "test '%s': unknown key '%s'%s (known: recording, worm_speed_rpm, gear_torque_Nm, "
                   "from_s, to_s, speed_ripple_pct, speed_ripple_order, kind, speed_profile)", tname,
                   name, hint);
}

/* [report]: how report.html draws (docs/validate.md) */
static int report_key(parse_ctx *p, const char *name, const char *v)
{
    if (strcmp(name, "spectra") != 0)
        return fail_at(p, p->line, GB_ECONFIG, "unknown key '%s' in [report] (known: spectra)", name);
    if (p->spectra_line)
        return fail_at(p, p->line, GB_ECONFIG, "key 'spectra' is given twice (first on line %d)",
                       p->spectra_line);
    p->spectra_line = p->line;
    if (strcmp(v, "linear") == 0)
        p->c->spectra_db = 0;
    else if (strcmp(v, "db") == 0)
        p->c->spectra_db = 1;
    else
        return fail_at(p, p->line, GB_ECONFIG, "spectra: '%s' is not linear or db", v);
    return 1;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    parse_ctx *p = user;
    if (p->failed)
        return 1;
    char tname[256];
    if (strcmp(section, "campaign") == 0)
        return campaign_key(p, name, value);
    if (strcmp(section, "tolerances") == 0)
        return tolerance_key(p, name, value);
    if (strcmp(section, "pairs") == 0)
        return pair_key(p, name, value);
    if (strcmp(section, "report") == 0)
        return report_key(p, name, value);
    if (strcmp(section, "housing") == 0)
        return housing_key(p, name, value);
    if (test_section_name(section, tname, sizeof tname))
        return test_key(p, tname, name, value);
    if (section[0] == '\0')
        return fail_at(p, p->line, GB_ECONFIG, "key '%s' before any section", name);
    return fail_at(p, p->line, GB_ECONFIG, "unknown section '[%s]'", section);
}

/* dir + "/" + rel, or rel when it is absolute; malloc'd */
static char *resolve(const char *dir, const char *rel)
{
    if (rel[0] == '/' || dir[0] == '\0') {
        return strdup(rel);
    }
    size_t n = strlen(dir) + strlen(rel) + 2;
    char *s = malloc(n);
    if (s != NULL)
        snprintf(s, n, "%s/%s", dir, rel);
    return s;
}

void gb_campaign_destroy(gb_campaign *c)
{
    if (c == NULL)
        return;
    free(c->path);
    free(c->name);
    free(c->description);
    free(c->params_path);
    free(c->tach_worm);
    free(c->tach_gear);
    free(c->tape_calibration);
    for (size_t i = 0; i < c->n_pairs; i++) {
        free(c->pairs[i].bench);
        free(c->pairs[i].model);
        free(c->pairs[i].housing);
        gb_housing_frf_destroy(c->pairs[i].frf);
    }
    free(c->pairs);
    for (size_t i = 0; i < c->n_tests; i++) {
        free(c->tests[i].name);
        free(c->tests[i].recording);
        free(c->tests[i].speed_profile);
    }
    free(c->tests);
    for (size_t i = 0; i < c->n_runups; i++) {
        free(c->runups[i].name);
        free(c->runups[i].recording);
        free(c->runups[i].speed_profile);
    }
    free(c->runups);
    free(c);
}

/* what the whole file says, checked once it is read */
static int finish(parse_ctx *p, const char *dir)
{
    gb_campaign *c = p->c;
    const char *path = p->path;
    if (c->n_pairs == 0)
        return gb_error_set(GB_ECONFIG, "%s:%d: no [pairs]: name at least one 'bench_channel = "
                            "model_channel' pair (e.g. acc_worm_y = bearing_worm_y)", path,
                            p->pairs_line ? p->pairs_line : p->line);
    if (c->n_tests == 0)
        return gb_error_set(GB_ECONFIG, "%s: no [test NAME] section: a campaign needs at least one test",
                            path);   /* (run-up tests are still among tests[] here) */
    for (size_t i = 0; i < c->n_pairs; i++) {
        if (strcmp(c->pairs[i].bench, c->tach_worm) == 0 || strcmp(c->pairs[i].bench, c->tach_gear) == 0)
            return gb_error_set(GB_ECONFIG, "%s:%d: pair '%s = %s': '%s' is a tach channel", path,
                                c->pairs[i].line, c->pairs[i].bench, c->pairs[i].model,
                                c->pairs[i].bench);
    }
    if (strcmp(c->tach_worm, c->tach_gear) == 0)
        return gb_error_set(GB_ECONFIG, "%s:%d: tach_worm and tach_gear are both '%s'", path,
                            c->tach_gear_line ? c->tach_gear_line : c->tach_worm_line, c->tach_worm);
    for (size_t i = 0; i < c->n_tests; i++) {
        gb_campaign_test *t = &c->tests[i];
        if (t->speed_profile_line && t->kind_line && !t->runup)
            return gb_error_set(GB_ECONFIG, "%s:%d: test '%s' is declared steady (line %d) but has a "
                                "speed_profile: write kind = runup, or drop the speed_profile", path,
                                t->speed_profile_line, t->name, t->kind_line);
        if (t->speed_profile_line)
            t->runup = 1;
        if (t->runup && t->speed_line)
            return gb_error_set(GB_ECONFIG, "%s:%d: test '%s' is a run-up: it has no single "
                                "worm_speed_rpm (its speed law is speed_profile, or the worm tach's)",
                                path, t->speed_line, t->name);
        const char *missing = t->recording == NULL ? "recording" :
                              !t->speed_line && !t->runup ? "worm_speed_rpm" :
                              !t->torque_line ? "gear_torque_Nm" : NULL;
        if (missing != NULL)
            return gb_error_set(GB_ECONFIG, "%s:%d: test '%s' has no %s", path, t->line, t->name,
                                missing);
        if (!t->ripple_line != !t->ripple_order_line)
            return gb_error_set(GB_ECONFIG, "%s:%d: test '%s': %s without %s: give both (the ripple's "
                                "peak %% of the speed and its worm order)", path,
                                t->ripple_line ? t->ripple_line : t->ripple_order_line, t->name,
                                t->ripple_line ? "speed_ripple_pct" : "speed_ripple_order",
                                t->ripple_line ? "speed_ripple_order" : "speed_ripple_pct");
        if (!(t->from_s < t->to_s))
            return gb_error_set(GB_ECONFIG, "%s:%d: test '%s': from_s %g is not before to_s %g", path,
                                t->to_line, t->name, t->from_s, t->to_s);
        char *r = resolve(dir, t->recording);
        if (r == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        free(t->recording);
        t->recording = r;
        /* a law file is relative to the campaign too */
        if (t->speed_profile != NULL && strncasecmp(t->speed_profile, "ramp:", 5) != 0) {
            char *lp = resolve(dir, t->speed_profile);
            if (lp == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
            free(t->speed_profile);
            t->speed_profile = lp;
        }
    }
    /* the run-up tests apart: tests[] keeps the steady ones, for checks 1 and 2 */
    size_t n_steady = 0, n_runup = 0;
    for (size_t i = 0; i < c->n_tests; i++)
        n_runup += (size_t)c->tests[i].runup;
    if (n_runup > 0) {
        c->runups = malloc(n_runup * sizeof *c->runups);
        if (c->runups == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t i = 0; i < c->n_tests; i++) {
            if (c->tests[i].runup)
                c->runups[c->n_runups++] = c->tests[i];
            else
                c->tests[n_steady++] = c->tests[i];
        }
        c->n_tests = n_steady;
    }
    if (c->n_runup_orders == 0) {
        c->n_runup_orders = 2;
        c->runup_orders[0] = 1.0;
        c->runup_orders[1] = 2.0;
    }
    if (p->raw_tape != NULL && (c->tape_calibration = resolve(dir, p->raw_tape)) == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    if (housing_finish(p, dir) != GB_OK)
        return gb_error_code();
    /* the model's parameters */
    gb_params_init(&c->params);
    char def[GB_PATH_MAX];
    if (p->raw_params != NULL) {
        c->params_path = resolve(dir, p->raw_params);
        c->params_line = p->ckey_line[K_PARAMS];
    } else {
        if (gb_params_default_path(def, sizeof def) != GB_OK)
            return gb_error_prefix("%s: no 'params' key and no default parameter file: ", path);
        c->params_path = strdup(def);
    }
    if (c->params_path == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = gb_params_load(&c->params, c->params_path);
    if (rc != GB_OK) {
        if (c->params_line)
            return gb_error_prefix("%s:%d: params: ", path, c->params_line);
        return gb_error_prefix("%s: default parameters: ", path);
    }
    /* the tapes of the model follow the campaign's when it names them */
    if (c->worm_ppr > 0)
        c->params.worm_ppr = c->worm_ppr;
    if (c->gear_ppr > 0)
        c->params.gear_ppr = c->gear_ppr;
    if (c->name == NULL) {
        const char *base = strrchr(path, '/');
        base = base ? base + 1 : path;
        const char *dot = strrchr(base, '.');
        size_t n = dot && dot != base ? (size_t)(dot - base) : strlen(base);
        c->name = strndup(base, n);
    }
    if (c->description == NULL)
        c->description = strdup("");
    if (c->name == NULL || c->description == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    return GB_OK;
}

gb_campaign *gb_campaign_load(const char *path)
{
    if (path == NULL || path[0] == '\0') {
        gb_error_set(GB_EINVAL, "no campaign file given");
        return NULL;
    }
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    gb_campaign *c = calloc(1, sizeof *c);
    parse_ctx *p = calloc(1, sizeof *p);
    char *dir = NULL;
    int rc = GB_OK;
    if (c == NULL || p == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    c->samples_per_rev = 1024;
    c->sim_duration_s = NAN;
    c->line_frequency_hz = NAN;
    c->pulses = GB_PULSES_REPAIR;
    c->threshold = NAN;
    c->hysteresis = 0.1;
    c->tolerance = 0.35;
    gb_tolerances_init(&c->tol);
    c->path = strdup(path);
    c->tach_worm = strdup("tach_worm");
    c->tach_gear = strdup("tach_gear");
    const char *slash = strrchr(path, '/');
    dir = slash ? strndup(path, slash == path ? 1 : (size_t)(slash - path)) : strdup("");
    if (c->path == NULL || c->tach_worm == NULL || c->tach_gear == NULL || dir == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    p->c = c;
    p->path = path;
    p->f = f;
    int line = ini_parse_stream(reader, p, handler, p);
    int read_error = ferror(f);
    if (line == -2)
        rc = gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
    else if (read_error)
        rc = gb_error_set(GB_ENOINPUT, "cannot read '%s': %s", path, strerror(errno));
    else if (line > 0 && (p->failed == 0 || line < p->failed))
        rc = gb_error_set(GB_ECONFIG, "%s:%d: syntax error (expected '[section]' or 'key = value')",
                          path, line);
    else if (p->failed)
        rc = gb_error_set(p->failed_code, "%s:%d: %s", path, p->failed, p->msg);
    else
        rc = finish(p, dir);
done:
    fclose(f);
    free(dir);
    if (p != NULL) {
        free(p->raw_params);
        free(p->raw_tape);
        housing_free(p);
        free(p);
    }
    if (rc != GB_OK) {
        gb_campaign_destroy(c);
        return NULL;
    }
    return c;
}

int gb_campaign_set(gb_campaign *c, const char *assignment)
{
    if (c == NULL || assignment == NULL)
        return gb_error_set(GB_EINVAL, "campaign set: NULL argument");
    int rc = gb_params_set(&c->params, assignment);
    if (rc != GB_OK)
        return gb_error_prefix("--set '%s': ", assignment);
    return GB_OK;
}

int gb_campaign_select(gb_campaign *c, const char *const *names, size_t n)
{
    if (c == NULL || (n > 0 && names == NULL))
        return gb_error_set(GB_EINVAL, "campaign select: NULL argument");
    if (n == 0)
        return gb_error_set(GB_EINVAL, "no test selected");
    for (size_t i = 0; i < n; i++) {
        for (size_t j = 0; j < i; j++)
            if (strcmp(names[i], names[j]) == 0)
                return gb_error_set(GB_EINVAL, "test '%s' is selected twice", names[i]);
        if (find_test(c, names[i]) == NULL) {
            char list[768] = "";
            size_t used = 0;
            for (size_t k = 0; k < c->n_tests && used + 1 < sizeof list; k++)
                used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "",
                                         c->tests[k].name);
            for (size_t k = 0; k < c->n_runups && used + 1 < sizeof list; k++)
                used += (size_t)snprintf(list + used, sizeof list - used, "%s%s (run-up)",
                                         k || c->n_tests ? ", " : "", c->runups[k].name);
            return gb_error_set(GB_ENOTFOUND, "%s: no test '%s' (tests: %s)", c->path, names[i], list);
        }
    }
    keep_named(c->tests, &c->n_tests, names, n);
    keep_named(c->runups, &c->n_runups, names, n);
    return GB_OK;
}

static int readable(const char *path, char *why, size_t n)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        snprintf(why, n, "%s", strerror(errno));
        return 0;
    }
    fclose(f);
    return 1;
}

int gb_campaign_check_inputs(const gb_campaign *c)
{
    if (c == NULL)
        return gb_error_set(GB_EINVAL, "campaign: NULL argument");
    char why[256];
    for (size_t i = 0; i < c->n_tests + c->n_runups; i++) {
        const gb_campaign_test *t = i < c->n_tests ? &c->tests[i] : &c->runups[i - c->n_tests];
        if (!readable(t->recording, why, sizeof why))
            return gb_error_set(GB_ENOINPUT, "%s:%d: test '%s': cannot open '%s': %s", c->path,
                                t->recording_line, t->name, t->recording, why);
    }
    if (c->tape_calibration != NULL && !readable(c->tape_calibration, why, sizeof why))
        return gb_error_set(GB_ENOINPUT, "%s:%d: tape_calibration: cannot open '%s': %s", c->path,
                            c->tape_calibration_line, c->tape_calibration, why);
    return GB_OK;
}
