/* cli/angle_cli.h — what `tsa`, `resample` and `orders` share: one option parser for
 * the measurement-chain options (tach, ppr, samples per revolution, channels, ...),
 * reading the recording with just the channels needed, running gb_chain_run, and
 * writing angle-domain results as a recording whose "sample rate" is samples per
 * revolution. Errors are printed here; functions return the exit code. */
#ifndef GEARBENCH_ANGLE_CLI_H
#define GEARBENCH_ANGLE_CLI_H

#include <stddef.h>

#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/recording.h"
#include "tach_cli.h"
#include "cli.h"

/* which options a command accepts: bit i = option i of angle_cli_table */
enum {
    ANGLE_OPT_SPR = 1u << 0,        /* --samples-per-rev S (every command) */
    ANGLE_OPT_MESH = 1u << 1,       /* --mesh-order K */
    ANGLE_OPT_MAX_ORDER = 1u << 2,  /* --max-order K */
    ANGLE_OPT_CHANNELS = 1u << 3,   /* --channels a,b (every command) */
    ANGLE_OPT_MAX_SPEED = 1u << 4,  /* --max-speed-variation PCT */
    ANGLE_OPT_JSON = 1u << 5,       /* --json (every command) */
    ANGLE_OPT_FLOAT32 = 1u << 6,    /* --float32 (HDF5 output) */
    ANGLE_OPT_OUTPUT = 1u << 7,     /* -o FILE */
    ANGLE_OPT_JOBS = 1u << 10,      /* --jobs N (after the tach and recording groups) */
    ANGLE_OPT_TACH_REQUIRED = 1u << 16   /* not an option: --tach is required */
};
#define ANGLE_OPT_GROUPS (3u << 8)   /* the tach and recording groups */
#define ANGLE_OPT_ALWAYS (ANGLE_OPT_SPR | ANGLE_OPT_CHANNELS | ANGLE_OPT_JSON | ANGLE_OPT_GROUPS)
/* the angle-domain options (the tach and recording groups included as well): a
 * command's table is { CLI_INCLUDE(angle_cli_table, mask), ... } over an angle_args */
extern const cli_option angle_cli_table[];

typedef struct angle_args {
    const char *rec, *output;
    const char *tach;         /* = t.channel: the reference channel, or NULL */
    tach_cli t;               /* the tach group (docs/tach.md) */
    read_cli r;               /* --from/--to, --rate, --unit, --names */
    long samples_per_rev, mesh_order, max_order;
    cli_output out;           /* -o, --json (copied to output, json) */
    cli_list chan;            /* --channels a,b (items NULL-terminated, or NULL) */
    char **channels;          /* = chan.items */
    size_t n_channels;
    int json, float32;
    int have_spr;             /* --samples-per-rev given */
    double max_speed_variation;   /* fraction; NAN: the library's default */
    long jobs;                /* --jobs N: the chain's threads; 0: one per core */
} angle_args;

/* Parse argv (argv[0] = cmd) by cmd's table, which includes angle_cli_table with the
 * options of `allowed`. 0 on success, -1 after --help, else the usage exit code
 * (printed). Free with angle_args_free. */
int angle_parse(const gb_command *cmd, int argc, char **argv, unsigned allowed, angle_args *a);
void angle_args_free(angle_args *a);

/* An explicit --ppr against the tach channel's ppr attribute (the file opened, its
 * samples not read): 0, or the exit code (printed). */
int angle_check_ppr(const char *cmd, const angle_args *a);

/* The chain's options from the angle commands' arguments (tach, S, mesh order, channels,
 * span, jobs, --max-speed-variation; the grid's times dropped unless the signals are
 * kept): 0, or angle_check_ppr's exit code. */
int angle_chain_options(const char *cmd, const angle_args *a, int keep_angle_signals,
                        gb_chain_options *opt);

/* Run the chain on the file a->rec (gb_chain_run_file: only the tach and the channels
 * processed are read). 0 and *res on success; else the exit code (printed). */
int angle_run_chain(const char *cmd, const angle_args *a, int keep_angle_signals,
                    gb_chain_result **res);

/* Refuse an -o that names the input file itself (64, printed), else 0. */
int angle_check_output(const char *cmd, const angle_args *a);

/* Write a recording to a->output (.csv -> CSV, else HDF5, float32 on request);
 * 0 or the exit code (printed). */
int angle_write(const char *cmd, const angle_args *a, const gb_recording *out);

/* The analysed revolutions' first and last tach edge times (s on the recording's
 * clock): the result's, or found among the tach's edges for a library that leaves
 * them 0. */
void angle_edge_span(const gb_chain_result *res, double *first_s, double *last_s);
/* "revolutions", "first_edge_s", "last_edge_s", "repairs" into doc */
int angle_json_span(json_t *doc, const gb_chain_result *res);
/* the same as text lines on stdout */
void angle_print_span(const gb_chain_result *res, const char *tach);

/* Metadata every angle-domain output carries: domain = "angle", samples_per_rev,
 * revolutions, mean_rpm, reference_tach, theta_start_rad, first_edge_s, last_edge_s. */
int angle_set_meta(gb_recording *out, const gb_chain_result *res, const char *tach);

#endif
