/* The tach and recording option groups every command shares: see tach_cli.h. */
#include "tach_cli.h"
#include "gearbench/chain.h"
#include "cli.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const tach_names[TO_COUNT] = {
    "tach", "edges", "angle", "counts-per-rev", "ppr", "ppr-override", "threshold",
    "hysteresis", "rising", "falling", "tolerance", "repair-pulses", "tape-correction"};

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

/* after any option of the group: it was given */
static int tach_given(void *base, const cli_option *o, const char *name, const char *arg)
{
    tach_cli *t = base;
    t->set |= 1u << o->id;
    return GB_OK;
}

/* --tach, --edges, --angle: one reference */
static int tach_reference(void *base, const cli_option *o, const char *name, const char *arg)
{
    tach_cli *t = base;
    if (t->channel != NULL) {
        const char *was = t->source == GB_TACH_EDGES ? t->names[TO_EDGES] :
                          t->source == GB_TACH_ANGLE ? t->names[TO_ANGLE] : t->names[TO_TACH];
        return gb_error_set(GB_EINVAL, "%s %s: the reference is already %s %s (give one of %s, "
                            "%s, %s)", name, arg, was, t->channel, t->names[TO_TACH],
                            t->names[TO_EDGES], t->names[TO_ANGLE]);
    }
    if (arg[0] == '\0')
        return gb_error_set(GB_EINVAL, "%s: an empty channel name", name);
    t->channel = arg;
    t->source = o->id == TO_EDGES ? GB_TACH_EDGES : o->id == TO_ANGLE ? GB_TACH_ANGLE : GB_TACH_PULSES;
    t->set |= (1u << TO_TACH) | (1u << o->id);
    return GB_OK;
}

const cli_option tach_cli_table[] = {
    CLI_SECTION("the tach (docs/tach.md)"),
    CLI_CALLBACK("tach", 0, tach_reference, TO_TACH, "CH", "the tach channel: a sampled pulse train"),
    CLI_CALLBACK("edges", 0, tach_reference, TO_EDGES, "CH",
                 "instead: a channel of edge times in s (an edge list)"),
    CLI_CALLBACK("angle", 0, tach_reference, TO_ANGLE, "CH",
                 "instead: an encoder's cumulative shaft angle (rad)"),
    CLI_DOUBLE("counts-per-rev", 0, tach_cli, counts_per_rev, 1.0, 1e12, 0, "C",
               "with --angle: the channel holds counts, C per revolution", .fn = tach_given, .id = TO_CPR),
    CLI_INT("ppr", 0, tach_cli, ppr, 1, 1000000, 0, "N",
            "edges per revolution (default: the channel's ppr attribute; with --angle: knots per "
            "revolution, default the attribute or 64)", .fn = tach_given, .id = TO_PPR),
    CLI_FLAG("ppr-override", 0, tach_cli, ppr_override,
             "use --ppr although the channel's ppr attribute differs (without it, a contradiction "
             "is refused, exit 64)", .fn = tach_given, .id = TO_PPR_OVERRIDE),
    CLI_DOUBLE("threshold", 0, tach_cli, threshold, -INFINITY, INFINITY, 0, "V",
               "edge level in the channel's unit; an explicit level always wins (default: midway "
               "between the signal's two levels)", .fn = tach_given, .id = TO_THRESHOLD),
    CLI_DOUBLE("hysteresis", 0, tach_cli, hysteresis, 0.0, 0.5, CLI_HI_OPEN, "F",
               "fraction of the pulse span (default 0.1)", .fn = tach_given, .id = TO_HYSTERESIS),
    CLI_FLAG_VALUE("rising", tach_cli, falling, 0, "rising edges (the default)", .fn = tach_given,
                   .id = TO_RISING),
    CLI_FLAG_VALUE("falling", tach_cli, falling, 1, "falling edges", .fn = tach_given, .id = TO_FALLING),
    CLI_DOUBLE("tolerance", 0, tach_cli, tolerance, 0.0, 0.5, CLI_LO_OPEN | CLI_HI_OPEN, "F",
               "pulse check: an interval off its neighbours' median by more than F is irregular "
               "(default 0.35)", .fn = tach_given, .id = TO_TOLERANCE),
    CLI_FLAG("repair-pulses", 0, tach_cli, repair,
             "insert missing and drop extra pulses, listing each with its time (default: refuse "
             "them, exit 65 naming the time)", .fn = tach_given, .id = TO_REPAIR),
    CLI_FLAG("tape-correction", 0, tach_cli, tape_correction,
             "estimate the zebra tape's stripe angles from this recording (removes everything "
             "synchronous with this shaft from its own angle: docs/tach.md)", .fn = tach_given,
             .id = TO_TAPE),
    CLI_END_OPTIONS
};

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
void read_cli_init(read_cli *r)
{
    memset(r, 0, sizeof *r);
    r->to_s = INFINITY;
}

void read_cli_free(read_cli *r)
{
    cli_strings_free(&r->units);
}

static int read_given(void *base, const cli_option *o, const char *name, const char *arg)
{
    read_cli *r = base;
    r->set |= 1u << o->id;
    return GB_OK;
}

const cli_option read_cli_table[] = {
    CLI_SECTION("reading the recording"),
    CLI_STRING("names", 0, read_cli, names, "a,b,c", "channel names of an audio-file recording",
               .fn = read_given, .id = RO_NAMES),
    CLI_DOUBLE("from", 0, read_cli, from_s, 0.0, 1e9, 0, "S",
               "analyse only the recording from S seconds after its first sample (default: all of it)",
               .fn = read_given, .id = RO_FROM),
    CLI_DOUBLE("to", 0, read_cli, to_s, 0.0, 1e9, 0, "S",
               "... up to S seconds after its first sample", .fn = read_given, .id = RO_TO),
    CLI_DOUBLE("rate", 0, read_cli, rate_hz, 1e-6, 1e12, 0, "HZ",
               "the sample rate of channels whose file carries none", .fn = read_given, .id = RO_RATE),
    CLI_KEYVAL("unit", read_cli, units, "CHANNEL=UNIT",
               "the unit of channel CHANNEL (replaces the file's; repeatable)", .fn = read_given,
               .id = RO_UNIT),
    CLI_END_OPTIONS
};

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
    ro->units = r->units.v;
    ro->n_units = r->units.n;
}

/* ---- what every chain output says --------------------------------------------------- */
int tach_cli_json_span(json_t *doc, size_t revolutions, double first_s, double last_s,
                       const gb_pulse_report *pr, double offset_s)
{
    json_t *reps = json_array();
    if (reps == NULL)
        return GB_ENOMEM;
    gb_json_set(doc, "revolutions", json_integer((json_int_t)revolutions));
    gb_json_set(doc, "first_edge_s", json_real(first_s + offset_s));
    gb_json_set(doc, "last_edge_s", json_real(last_s + offset_s));
    for (size_t i = 0; pr != NULL && i < pr->n_repairs; i++) {
        json_t *o = json_object();
        if (o == NULL) {
            json_decref(reps);
            return GB_ENOMEM;
        }
        gb_json_set(o, "time_s", json_real(pr->repairs[i].time_s + offset_s));
        gb_json_set(o, "kind", gb_json_text(pr->repairs[i].kind == GB_PULSE_INSERTED ? "inserted"
                                                                                              : "removed"));
        json_array_append_new(reps, o);
    }
    gb_json_set(doc, "repairs", reps);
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
