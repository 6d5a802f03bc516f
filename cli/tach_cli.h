/* cli/tach_cli.h — the option groups every command that reads a tach or a recording
 * shares, in one place: their option tables (options.h), the consistency checks and
 * the conversion to the library's option structs (gb_tach_options, gb_chain_options,
 * gb_read_options). A command includes the groups in its own table with CLI_GROUP at
 * the offset of its tach_cli / read_cli, and so every command spells the same thing
 * the same way (docs/tach.md, docs/cli.md list them).
 * `te` has two tachs: it uses the tach group twice with the prefixes "worm-" and
 * "gear-" (--worm-ppr, --gear-threshold, ...) and once unprefixed for what both share
 * (--threshold, --falling, --repair-pulses ...), the prefixed values winning. */
#ifndef GEARBENCH_TACH_CLI_H
#define GEARBENCH_TACH_CLI_H

#include <jansson.h>
#include <stddef.h>

#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"
#include "options.h"

/* the tach group, one bit each in a mask */
enum {
    TO_TACH,          /* --tach CH          a sampled pulse train */
    TO_EDGES,         /* --edges CH         a channel of edge times (s) instead */
    TO_ANGLE,         /* --angle CH         an encoder angle channel instead */
    TO_CPR,           /* --counts-per-rev C with --angle: counts, C per revolution */
    TO_PPR,           /* --ppr N */
    TO_PPR_OVERRIDE,  /* --ppr-override     --ppr wins over the channel's attribute */
    TO_THRESHOLD,     /* --threshold V      an explicit level (always wins) */
    TO_HYSTERESIS,    /* --hysteresis F */
    TO_RISING,        /* --rising */
    TO_FALLING,       /* --falling */
    TO_TOLERANCE,     /* --tolerance F */
    TO_REPAIR,        /* --repair-pulses */
    TO_TAPE,          /* --tape-correction */
    TO_COUNT
};
#define TACH_CLI_ALL ((1u << TO_COUNT) - 1u)
/* what a second tach (te) and the shared defaults of two tachs take */
#define TACH_CLI_SHARED ((1u << TO_THRESHOLD) | (1u << TO_HYSTERESIS) | (1u << TO_RISING) | \
                         (1u << TO_FALLING) | (1u << TO_TOLERANCE) | (1u << TO_REPAIR) | \
                         (1u << TO_PPR_OVERRIDE))

typedef struct tach_cli {
    const char *prefix;       /* "" or "worm-" / "gear-" */
    unsigned set;             /* bit TO_x: the option was given */
    const char *channel;      /* from --tach, --edges or --angle; NULL: none given */
    gb_tach_source source;
    double counts_per_rev;    /* 0: the angle channel is in rad */
    long ppr;                 /* 0: the channel's attribute */
    int ppr_override;
    double threshold;         /* NAN: automatic */
    double hysteresis;        /* 0.1 */
    int falling;
    double tolerance;         /* 0.35 */
    int repair;
    int tape_correction;
    char names[TO_COUNT][40]; /* "--PREFIXname" of each option, for messages */
} tach_cli;

void tach_cli_init(tach_cli *t, const char *prefix);
/* The group's table, entry i = option TO_i (a mask of bits 1u << TO_x selects); the
 * struct it fills is a tach_cli initialised with the same prefix as CLI_GROUP gives. */
extern const cli_option tach_cli_table[];
/* Fields t did not get from its own options are taken from `common`. */
void tach_cli_inherit(tach_cli *t, const tach_cli *common);
/* Consistency of the options given (one of --tach/--edges/--angle, --counts-per-rev
 * only with --angle, --rising xor --falling, no pulse options on an angle): 0, or the
 * usage exit code (printed). */
int tach_cli_check(const char *cmd, const tach_cli *t);
/* The tach options with ppr (already resolved). */
void tach_cli_to_tach_options(const tach_cli *t, int ppr, gb_tach_options *o);
/* The chain's reference: tach name, source, counts per rev, tach options (ppr as
 * given: 0 = the attribute). */
void tach_cli_to_chain(const tach_cli *t, gb_chain_options *co);
/* The pulses per revolution to use for channel `t->channel` whose file attribute is
 * attr (0: none): --ppr when given (refused with 64, printed, when it contradicts a
 * non-zero attribute without --ppr-override), else the attribute, else `fallback`
 * (0: none, refused with 64 naming --ppr). 0 and *ppr, or the exit code. */
int tach_cli_resolve_ppr(const char *cmd, const tach_cli *t, int attr, int fallback, int *ppr);
/* The tach from channel ch: pulses, edge list or angle as t says; the channel's samples
 * (pulses, angle) or edge times within [from_s, to_s] only (s from the channel's
 * first sample; from 0, to INFINITY: all), times kept on the channel's clock: the
 * tach's times are then offset by *offset_s (>= 0), which the caller adds to every
 * time it reports. NULL with the library's error (prefixed with the channel). */
gb_tach *tach_cli_build(const tach_cli *t, const gb_channel *ch, int ppr, const gb_tach_options *o,
                        double from_s, double to_s, double *offset_s);
/* "sinc", "edge-list" or "angle" (pulses with GB_EDGE_LINEAR: "linear") */
const char *tach_cli_method(const tach_cli *t, const gb_tach_options *o);

/* ---- reading a recording ------------------------------------------------------------ */
enum { RO_NAMES, RO_FROM, RO_TO, RO_RATE, RO_UNIT, RO_COUNT };
#define READ_CLI_ALL ((1u << RO_COUNT) - 1u)

typedef struct read_cli {
    unsigned set;
    const char *names;        /* --names a,b,c */
    double from_s, to_s;      /* --from S --to S; 0 and INFINITY */
    double rate_hz;           /* --rate HZ; 0: the file's */
    cli_strings units;        /* --unit CH=UNIT, repeatable */
} read_cli;

void read_cli_init(read_cli *r);
void read_cli_free(read_cli *r);
/* the group's table, entry i = option RO_i */
extern const cli_option read_cli_table[];
/* --from below --to: 0 or 64 (printed) */
int read_cli_check(const char *cmd, const read_cli *r);
/* format auto, names, rate, units (channels left to the caller) */
void read_cli_to_options(const read_cli *r, gb_read_options *ro);
/* gb_recording_read with these options and only `channels` (NULL: all); NULL with
 * the error printed and *exit_code set. */
gb_recording *read_cli_read(const char *cmd, const read_cli *r, const char *path,
                            const char *const *channels, size_t n_channels, int *exit_code);
/* [first, end) of the samples of a channel at fs with n samples within the span */
void read_cli_span(const read_cli *r, double fs, size_t n, size_t *first, size_t *end);


/* ---- what every chain output says --------------------------------------------------- */
/* {"revolutions", "first_edge_s", "last_edge_s", "repairs": [{"time_s", "kind"}]} keys
 * added to doc (times + offset_s); the repairs from the report (may be NULL). */
int tach_cli_json_span(json_t *doc, size_t revolutions, double first_s, double last_s,
                       const gb_pulse_report *pr, double offset_s);
/* "N revolutions from A s to B s" and the repair list, one line each, on stdout */
void tach_cli_print_span(const char *label, size_t revolutions, double first_s, double last_s,
                         const gb_pulse_report *pr, double offset_s);

#endif
