/* The tach and recording option groups every command shares: see tach_cli.h. */
#include "tach_cli.h"
#include "gearbench/chain.h"
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const tach_names[TO_COUNT] = {
    "tach", "edges", "angle", "counts-per-rev", "ppr", "ppr-override", "threshold",
    "hysteresis", "rising", "falling", "tolerance", "repair-pulses", "tape-correction"};
static const int tach_has_arg[TO_COUNT] = {1, 1, 1, 1, 1, 0, 1, 1, 0, 0, 1, 0, 0};

void tach_cli_init(tach_cli *t, const char *prefix)
{
    memset(t, 0, sizeof *t);
    t->prefix = prefix ? prefix : "";
    t->source = GB_TACH_PULSES;
    t->threshold = NAN;
    t->hysteresis = 0.1;
    t->tolerance = 0.35;
    for (int i = 0; i < TO_COUNT; i++)
        snprintf(t->names[i], sizeof t->names[i], "--%s%s", t->prefix, tach_names[i]);
}

void tach_cli_options(tach_cli *t, unsigned mask, int id_base, struct option *opts, size_t *n)
{
    for (int i = 0; i < TO_COUNT; i++) {
        if (!(mask & (1u << i)))
            continue;
        opts[*n] = (struct option){ t->names[i] + 2, tach_has_arg[i] ? required_argument : no_argument,
                                    NULL, id_base + i };
        (*n)++;
    }
    opts[*n] = (struct option){ NULL, 0, NULL, 0 };
}

int tach_cli_parse(tach_cli *t, int id_base, int id, const char *arg, int *handled)
{
    *handled = 0;
    if (id < id_base || id >= id_base + TO_COUNT)
        return GB_OK;
    *handled = 1;
    int k = id - id_base;
    const char *name = t->names[k];
    int rc = GB_OK;
    if ((k == TO_TACH || k == TO_EDGES || k == TO_ANGLE) && t->channel != NULL) {
        const char *was = t->source == GB_TACH_EDGES ? t->names[TO_EDGES] :
                          t->source == GB_TACH_ANGLE ? t->names[TO_ANGLE] : t->names[TO_TACH];
        return gb_error_set(GB_EINVAL, "%s %s: the reference is already %s %s (give one of %s, "
                            "%s, %s)", name, arg, was, t->channel, t->names[TO_TACH],
                            t->names[TO_EDGES], t->names[TO_ANGLE]);
    }
    switch (k) {
    case TO_TACH: t->channel = arg; t->source = GB_TACH_PULSES; break;
    case TO_EDGES: t->channel = arg; t->source = GB_TACH_EDGES; break;
    case TO_ANGLE: t->channel = arg; t->source = GB_TACH_ANGLE; break;
    case TO_CPR: rc = cli_parse_double(name, arg, 1.0, 1e12, &t->counts_per_rev); break;
    case TO_PPR: rc = cli_parse_int(name, arg, 1, 1000000, &t->ppr); break;
    case TO_PPR_OVERRIDE: t->ppr_override = 1; break;
    case TO_THRESHOLD: rc = cli_parse_double(name, arg, -1e300, 1e300, &t->threshold); break;
    case TO_HYSTERESIS:
        rc = cli_parse_double(name, arg, 0.0, 0.5, &t->hysteresis);
        if (rc == GB_OK && t->hysteresis >= 0.5)
            rc = gb_error_set(GB_EINVAL, "%s: '%s' is not in [0, 0.5)", name, arg);
        break;
    case TO_RISING: t->falling = 0; break;
    case TO_FALLING: t->falling = 1; break;
    case TO_TOLERANCE:
        rc = cli_parse_double(name, arg, 0.0, 0.5, &t->tolerance);
        if (rc == GB_OK && !(t->tolerance > 0.0 && t->tolerance < 0.5))
            rc = gb_error_set(GB_EINVAL, "%s: '%s' is not in (0, 0.5)", name, arg);
        break;
    case TO_REPAIR: t->repair = 1; break;
    case TO_TAPE: t->tape_correction = 1; break;
    }
    if (rc == GB_OK) {
        if (k == TO_EDGES || k == TO_ANGLE)
            t->set |= 1u << TO_TACH;
        t->set |= 1u << k;
    }
    return rc;
}

void tach_cli_inherit(tach_cli *t, const tach_cli *c)
{
#define TAKE(bit, field) do { if (!(t->set & (1u << (bit))) && (c->set & (1u << (bit)))) \
                                  t->field = c->field; } while (0)
    TAKE(TO_PPR_OVERRIDE, ppr_override);
    TAKE(TO_THRESHOLD, threshold);
    TAKE(TO_HYSTERESIS, hysteresis);
    TAKE(TO_TOLERANCE, tolerance);
    TAKE(TO_REPAIR, repair);
    TAKE(TO_TAPE, tape_correction);
#undef TAKE
    if (!(t->set & ((1u << TO_RISING) | (1u << TO_FALLING))) &&
        (c->set & ((1u << TO_RISING) | (1u << TO_FALLING))))
        t->falling = c->falling;
}

int tach_cli_check(const char *cmd, const tach_cli *t)
{
    if ((t->set & (1u << TO_RISING)) && (t->set & (1u << TO_FALLING)))
        return cli_usage(cmd, "%s and %s exclude each other", t->names[TO_RISING], t->names[TO_FALLING]);
    if ((t->set & (1u << TO_CPR)) && t->source != GB_TACH_ANGLE)
        return cli_usage(cmd, "%s needs %s CH", t->names[TO_CPR], t->names[TO_ANGLE]);
    if (t->source == GB_TACH_ANGLE && (t->tape_correction || t->repair))
        return cli_usage(cmd, "an angle channel is taken as exact: no %s or %s with %s",
                         t->names[TO_TAPE], t->names[TO_REPAIR], t->names[TO_ANGLE]);
    if (t->source == GB_TACH_EDGES &&
        (t->set & ((1u << TO_THRESHOLD) | (1u << TO_HYSTERESIS) | (1u << TO_RISING) | (1u << TO_FALLING))))
        return cli_usage(cmd, "%s CH holds edge times: %s, %s and %s/%s do not apply",
                         t->names[TO_EDGES], t->names[TO_THRESHOLD], t->names[TO_HYSTERESIS],
                         t->names[TO_RISING], t->names[TO_FALLING]);
    if ((t->set & (1u << TO_PPR_OVERRIDE)) && !(t->set & (1u << TO_PPR)) && t->prefix[0] == '\0' &&
        t->channel != NULL)
        return cli_usage(cmd, "%s needs %s N", t->names[TO_PPR_OVERRIDE], t->names[TO_PPR]);
    return 0;
}

void tach_cli_to_tach_options(const tach_cli *t, int ppr, gb_tach_options *o)
{
    gb_tach_options_init(o, ppr);
    o->edges.threshold = t->threshold;
    o->edges.hysteresis = t->hysteresis;
    o->edges.polarity = t->falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
    o->policy = t->repair ? GB_PULSES_REPAIR : GB_PULSES_REFUSE;
    o->tolerance = t->tolerance;
    o->tape_correction = t->tape_correction;
}

void tach_cli_to_chain(const tach_cli *t, gb_chain_options *co)
{
    co->tach = t->channel;
    co->tach_source = t->source;
    co->counts_per_rev = t->counts_per_rev;
    tach_cli_to_tach_options(t, (int)t->ppr, &co->tach_opt);
}

int tach_cli_resolve_ppr(const char *cmd, const tach_cli *t, int attr, int fallback, int *ppr)
{
    if (t->ppr > 0) {
        if (attr > 0 && attr != t->ppr && !t->ppr_override)
            return cli_usage(cmd, "channel '%s' has ppr %d in the file; %s %ld contradicts it: give "
                             "%s to use %ld", t->channel, attr, t->names[TO_PPR], t->ppr,
                             t->names[TO_PPR_OVERRIDE], t->ppr);
        *ppr = (int)t->ppr;
        return 0;
    }
    *ppr = attr > 0 ? attr : fallback;
    if (*ppr <= 0)
        return cli_usage(cmd, "channel '%s' has no ppr attribute: give %s N", t->channel,
                         t->names[TO_PPR]);
    return 0;
}

void read_cli_span(const read_cli *r, double fs, size_t n, size_t *first, size_t *end)
{
    double a = ceil(r->from_s * fs - 1e-9), b = isfinite(r->to_s) ? floor(r->to_s * fs + 1e-9) + 1.0 : (double)n;
    if (a < 0.0)
        a = 0.0;
    if (b > (double)n)
        b = (double)n;
    if (b < a)
        b = a;
    *first = (size_t)a;
    *end = (size_t)b;
}

gb_tach *tach_cli_build(const tach_cli *t, const gb_channel *ch, int ppr, const gb_tach_options *o,
                        double from_s, double to_s, double *offset_s)
{
    *offset_s = 0.0;
    gb_tach *tach = NULL;
    if (t->source == GB_TACH_EDGES) {
        size_t a = 0, b = ch->length;
        while (a < b && ch->data[a] < from_s)
            a++;
        while (b > a && ch->data[b - 1] > to_s)
            b--;
        tach = gb_tach_from_edges(ch->data + a, b - a, o);
    } else {
        read_cli r = { .from_s = from_s, .to_s = to_s };
        size_t a, b;
        read_cli_span(&r, ch->sample_rate, ch->length, &a, &b);
        *offset_s = (double)a / ch->sample_rate;
        if (t->source == GB_TACH_ANGLE)
            tach = gb_tach_from_angle(ch->data + a, b - a, ch->sample_rate, t->counts_per_rev, o);
        else
            tach = gb_tach_from_pulses(ch->data + a, b - a, ch->sample_rate, o);
    }
    if (tach == NULL) {
        if (*offset_s > 0.0)
            gb_error_prefix("channel '%s' from %g s to %g s (the times that follow count from %g s): ",
                            ch->name, from_s, to_s, *offset_s);
        else if (from_s > 0.0 || isfinite(to_s))
            gb_error_prefix("channel '%s' from %g s to %g s: ", ch->name, from_s, to_s);
        else
            gb_error_prefix("channel '%s': ", ch->name);
    }
    return tach;
}

const char *tach_cli_method(const tach_cli *t, const gb_tach_options *o)
{
    if (t->source == GB_TACH_EDGES)
        return "edge-list";
    if (t->source == GB_TACH_ANGLE)
        return "angle";
    return o->edges.method == GB_EDGE_LINEAR ? "linear" : "sinc";
}

/* ---- reading a recording ------------------------------------------------------------ */
static const char *const read_names[RO_COUNT] = {"names", "from", "to", "rate", "unit"};

void read_cli_init(read_cli *r)
{
    memset(r, 0, sizeof *r);
    r->to_s = INFINITY;
}

void read_cli_free(read_cli *r)
{
    free(r->units);
    r->units = NULL;
    r->n_units = r->cap_units = 0;
}

void read_cli_options(unsigned mask, int id_base, struct option *opts, size_t *n)
{
    for (int i = 0; i < RO_COUNT; i++) {
        if (!(mask & (1u << i)))
            continue;
        opts[*n] = (struct option){ read_names[i], required_argument, NULL, id_base + i };
        (*n)++;
    }
    opts[*n] = (struct option){ NULL, 0, NULL, 0 };
}

int read_cli_parse(read_cli *r, int id_base, int id, const char *arg, int *handled)
{
    *handled = 0;
    if (id < id_base || id >= id_base + RO_COUNT)
        return GB_OK;
    *handled = 1;
    int k = id - id_base, rc = GB_OK;
    switch (k) {
    case RO_NAMES: r->names = arg; break;
    case RO_FROM: rc = cli_parse_double("--from", arg, 0.0, 1e9, &r->from_s); break;
    case RO_TO: rc = cli_parse_double("--to", arg, 0.0, 1e9, &r->to_s); break;
    case RO_RATE:
        rc = cli_parse_double("--rate", arg, 1e-6, 1e12, &r->rate_hz);
        break;
    case RO_UNIT: {
        const char *eq = strchr(arg, '=');
        if (eq == NULL || eq == arg)
            return gb_error_set(GB_EINVAL, "--unit: '%s' is not CHANNEL=UNIT", arg);
        if (r->n_units == r->cap_units) {
            size_t cap = r->cap_units ? 2 * r->cap_units : 4;
            const char **u = realloc(r->units, cap * sizeof *u);
            if (u == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
            r->units = u;
            r->cap_units = cap;
        }
        r->units[r->n_units++] = arg;
        break;
    }
    }
    if (rc == GB_OK)
        r->set |= 1u << k;
    return rc;
}

int read_cli_check(const char *cmd, const read_cli *r)
{
    if (!(r->from_s < r->to_s))
        return cli_usage(cmd, "--from %g is not before --to %g", r->from_s, r->to_s);
    return 0;
}

void read_cli_to_options(const read_cli *r, gb_read_options *ro)
{
    memset(ro, 0, sizeof *ro);
    ro->format = GB_FORMAT_AUTO;
    ro->names = r->names;
    ro->rate_hz = r->rate_hz;
    ro->units = r->units;
    ro->n_units = r->n_units;
}

/* ---- what every chain output says --------------------------------------------------- */
int tach_cli_json_span(json_t *doc, size_t revolutions, double first_s, double last_s,
                       const gb_pulse_report *pr, double offset_s)
{
    json_t *reps = json_array();
    if (reps == NULL)
        return GB_ENOMEM;
    json_object_set_new(doc, "revolutions", json_integer((json_int_t)revolutions));
    json_object_set_new(doc, "first_edge_s", json_real(first_s + offset_s));
    json_object_set_new(doc, "last_edge_s", json_real(last_s + offset_s));
    for (size_t i = 0; pr != NULL && i < pr->n_repairs; i++) {
        json_t *o = json_object();
        if (o == NULL) {
            json_decref(reps);
            return GB_ENOMEM;
        }
        json_object_set_new(o, "time_s", json_real(pr->repairs[i].time_s + offset_s));
        json_object_set_new(o, "kind", json_string(pr->repairs[i].kind == GB_PULSE_INSERTED ? "inserted"
                                                                                              : "removed"));
        json_array_append_new(reps, o);
    }
    json_object_set_new(doc, "repairs", reps);
    return GB_OK;
}

void tach_cli_print_span(const char *label, size_t revolutions, double first_s, double last_s,
                         const gb_pulse_report *pr, double offset_s)
{
    printf("%s: %zu revolutions from %.6f s to %.6f s\n", label, revolutions, first_s + offset_s,
           last_s + offset_s);
    if (pr == NULL)
        return;
    if (pr->n_repairs > 0) {
        printf("%s: %zu pulse repairs:", label, pr->n_repairs);
        for (size_t i = 0; i < pr->n_repairs; i++)
            printf(" %s at %.6f s%s", pr->repairs[i].kind == GB_PULSE_INSERTED ? "inserted" : "removed",
                   pr->repairs[i].time_s + offset_s, i + 1 < pr->n_repairs ? "," : "");
        printf("\n");
    } else if (pr->missing > 0 || pr->extra > 0) {
        /* a library that counts but does not list */
        printf("%s: %zu missing and %zu extra pulses repaired (the first at %.6f s)\n", label,
               pr->missing, pr->extra, pr->first_bad_time + offset_s);
    }
}

gb_recording *read_cli_read(const char *cmd, const read_cli *r, const char *path,
                            const char *const *channels, size_t n_channels, int *exit_code)
{
    gb_read_options ro;
    read_cli_to_options(r, &ro);
    ro.channels = channels;
    ro.n_channels = n_channels;
    gb_recording *rec = gb_recording_read(path, &ro);
    if (rec == NULL)
        *exit_code = cli_fail(cmd, gb_error_code(), NULL);
    return rec;
}
