/* cli/cli.h — what every subcommand shares: the command record, strict number
 * parsing, error reporting with sysexits codes, reading inputs, printing JSON and
 * checking that stdout was written. The science lives in the library; a command
 * declares its options (options.h), calls the library and prints. */
#ifndef GEARBENCH_CLI_H
#define GEARBENCH_CLI_H

#include <stddef.h>
#include <jansson.h>

#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "options.h"

/* One subcommand. Each cli/cmd_NAME.c defines `const gb_command gb_cmd_NAME`; the
 * build generates the table from the file names. `run` gets argv[0] = "NAME" and
 * parses it with cli_parse (options.h) by the command's tables, from which its
 * --help and the man page are generated too. */
#define CLI_CMD_NUMBERS 0x1u   /* an argument like "-1.5" is a positional, not an option */
typedef struct gb_command {
    const char *name;
    const char *summary;       /* one line for `gearbench --help` */
    const char *synopsis;      /* usage lines after "gearbench NAME " (NULL: generated) */
    const char *description;   /* the prose after the usage line */
    const struct cli_option *options;          /* its option table */
    const struct cli_positional *positionals;  /* its arguments */
    const char *epilog;        /* examples and exit codes, after the options */
    unsigned flags;            /* CLI_CMD_x */
    int (*run)(int argc, char **argv);
} gb_command;

/* The command table (cli/commands.c) and lookup. */
extern const gb_command *const gb_commands[];
extern const size_t gb_command_count;
const gb_command *cli_find_command(const char *name);

/* "gearbench NAME: message" on stderr, with the library's last message when fmt is
 * NULL; returns the exit code for `code`. */
int cli_fail(const char *cmd, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* A usage error: the message, then "try 'gearbench NAME --help'"; returns 64. */
int cli_usage(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The closest of `candidates[n]` to `word` (edit distance, or one a prefix of the
 * other), or NULL when none is close: for "did you mean". */
const char *cli_suggest(const char *word, const char *const *candidates, size_t n);

/* For a --set SECTION.KEY=VALUE whose key the model does not know: ": did you mean
 * SECTION.KEY2?" naming the nearest known key, else "" (a static string). */
const char *cli_param_hint(const char *assignment);

/* Strict parsing: the whole string must be a number in range, else GB_EINVAL with a
 * message naming the option ("--ppr: '0' is not an integer in [1, 100000]"). */
int cli_parse_int(const char *opt, const char *s, long lo, long hi, long *out);
int cli_parse_double(const char *opt, const char *s, double lo, double hi, double *out);

/* Split "a,b,c" into a NULL-terminated malloc'd array of malloc'd strings (empty
 * items rejected with GB_EINVAL); free with cli_free_list. */
int cli_split_list(const char *opt, const char *s, char ***items, size_t *n);
void cli_free_list(char **items);

/* Read a recording (names: --names value or NULL); on failure prints and returns
 * NULL with *exit_code set. */
gb_recording *cli_read_recording(const char *cmd, const char *path, const char *names,
                                 const char *const *channels, size_t n_channels, int *exit_code);

/* Print `doc` on stdout (compact unless pretty) and release it; then
 * cli_finish_stdout. */
int cli_print_json(const char *cmd, json_t *doc);
/* fflush + ferror on stdout: 0, or 74 with a message. */
int cli_finish_stdout(const char *cmd);

/* Output format from -o: ".csv" -> CSV, otherwise HDF5. */
gb_format cli_output_format(const char *path);
/* 1 when gb_recording_writer writes `format` to `path` a block at a time (HDF5, CSV,
 * WAV/W64/RF64, FLAC through a scratch file, MAT v5, TDMS, UFF58; MAT v4 and v7.3 it
 * holds whole itself). */
int cli_output_streams(const char *path, gb_format format);

/* A progress bar on stderr when it is a terminal (and GB_NO_PROGRESS is unset);
 * usable as a gb_progress_fn with user = label string. */
int cli_progress(double fraction, void *user);

#endif
