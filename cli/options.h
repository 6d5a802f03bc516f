/* cli/options.h — the table-driven option layer every subcommand uses (docs/cli.md),
 * after git's parse-options. A command declares its options once, in a table of
 * cli_option entries whose destinations are offsets into the command's own argument
 * struct; shared groups (the recording, tach, model and angle options) are tables of
 * their own, included with CLI_GROUP at the offset of their struct. From the tables
 * come the parse (value checks, did-you-mean, missing values, repeated options,
 * deprecated aliases), `gearbench CMD --help` and `gearbench --man`.
 *
 *   typedef struct { long spr; int json; const char *rec; } my_args;
 *   static const cli_option my_options[] = {
 *       CLI_INT("samples-per-rev", 0, my_args, spr, 4, 1 << 24, CLI_EVEN, "S", "..."),
 *       CLI_FLAG("json", 0, my_args, json, "print one JSON document"),
 *       CLI_END_OPTIONS
 *   };
 *   static const cli_positional my_args_pos[] = { CLI_ARG("REC", my_args, rec, 0, "..."), CLI_END_ARGS };
 *   ... cli_parse(&gb_cmd_my, argc, argv, &a)   0, or the exit code (message printed)
 *
 * Defaults are what the command puts in its struct before cli_parse. */
#ifndef GEARBENCH_CLI_OPTIONS_H
#define GEARBENCH_CLI_OPTIONS_H

#include <math.h>
#include <stddef.h>
#include <stdio.h>

typedef enum cli_kind {
    CLI_KIND_END = 0,
    CLI_KIND_SECTION,   /* a heading in --help and the man page: name = the title */
    CLI_KIND_GROUP,     /* a shared group: its table at `offset`, names with `prefix` */
    CLI_KIND_FLAG,      /* int = value (1 unless given) */
    CLI_KIND_INT,       /* long, within [lo, hi] (CLI_EVEN: even) */
    CLI_KIND_SIZE,      /* size_t, within [lo, hi] */
    CLI_KIND_DOUBLE,    /* double, finite, within lo..hi (CLI_LO_OPEN/CLI_HI_OPEN) */
    CLI_KIND_STRING,    /* const char * (a pointer into argv) */
    CLI_KIND_PATH,      /* const char *, a file name: not empty */
    CLI_KIND_CHOICE,    /* int = the index of the value in `choices` */
    CLI_KIND_STRINGS,   /* cli_strings: every value, in order (repeatable) */
    CLI_KIND_KEYVAL,    /* cli_strings: KEY=VALUE values, KEY not empty (repeatable) */
    CLI_KIND_LIST,      /* cli_list: a comma-separated list, empty items refused */
    CLI_KIND_CALLBACK   /* fn(base, o, name, arg) does all; takes a value iff metavar */
} cli_kind;

/* option flags */
#define CLI_REPEAT   0x01u   /* may be given more than once (the last value wins) */
#define CLI_EVEN     0x02u   /* CLI_INT: even */
#define CLI_LO_OPEN  0x04u   /* CLI_DOUBLE: lo itself excluded */
#define CLI_HI_OPEN  0x08u   /* CLI_DOUBLE: hi itself excluded */
#define CLI_OPTIONAL 0x10u   /* a positional that may be absent */
#define CLI_MANY     0x20u   /* a positional taking every remaining argument (cli_strings) */

/* A list of values into an argument struct: v[0..n) point into argv (or, for
 * CLI_KIND_LIST, malloc'd strings). Free with cli_strings_free / cli_list_free. */
typedef struct cli_strings {
    const char **v;
    size_t n, cap;
} cli_strings;
typedef struct cli_list {
    char **items;   /* NULL-terminated */
    size_t n;
} cli_list;
void cli_strings_free(cli_strings *s);
void cli_list_free(cli_list *l);

struct cli_option;
/* A callback (CLI_KIND_CALLBACK) or a hook run after an option's value was stored
 * (any kind): base is the struct the option's group lives in, name the option as
 * spelled ("--worm-ppr"), arg its value (NULL for a flag). Returns GB_OK, or an error
 * code with the message set (GB_EINVAL: a usage error, 64; others their exit code). */
typedef int (*cli_callback)(void *base, const struct cli_option *o, const char *name, const char *arg);

typedef struct cli_option {
    cli_kind kind;
    const char *name;        /* long name without "--" (a section's title) */
    char short_name;         /* 0: none */
    size_t offset;           /* of the destination in the struct */
    unsigned flags;
    double lo, hi;           /* ranges */
    int value;               /* CLI_KIND_FLAG: what is stored */
    const char *const *choices; /* CLI_KIND_CHOICE: NULL-terminated */
    const char *metavar;     /* "N", "FILE"; NULL for flags */
    const char *help;        /* one paragraph; wrapped by the help printer */
    const char *aliases;     /* "old|older": accepted, shown as deprecated */
    cli_callback fn;
    int id;                  /* passed to fn (e.g. the tach group's TO_x) */
    const struct cli_option *group;  /* CLI_KIND_GROUP */
    const char *prefix;      /* CLI_KIND_GROUP: "worm-" */
    unsigned mask;           /* CLI_KIND_GROUP: option i of the table (SECTIONs not counted)
                              * taken when bit i is set; 0: all */
} cli_option;

typedef struct cli_positional {
    const char *metavar;     /* "REC"; NULL ends the list */
    size_t offset;           /* const char *, or cli_strings with CLI_MANY */
    unsigned flags;          /* CLI_OPTIONAL, CLI_MANY */
    const char *help;
    const char *missing;     /* the message when it is absent: "no recording given" */
} cli_positional;

#define CLI_O_(k, n, s, T, f) .kind = (k), .name = (n), .short_name = (s), .offset = offsetof(T, f)
#define CLI_FLAG(n, s, T, f, help_, ...) { CLI_O_(CLI_KIND_FLAG, n, s, T, f), .value = 1, .help = (help_), __VA_ARGS__ }
#define CLI_FLAG_VALUE(n, T, f, v, help_, ...) { CLI_O_(CLI_KIND_FLAG, n, 0, T, f), .value = (v), .help = (help_), __VA_ARGS__ }
#define CLI_INT(n, s, T, f, lo_, hi_, fl, mv, help_, ...) \
    { CLI_O_(CLI_KIND_INT, n, s, T, f), .lo = (lo_), .hi = (hi_), .flags = (fl), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_SIZE(n, s, T, f, lo_, hi_, mv, help_, ...) \
    { CLI_O_(CLI_KIND_SIZE, n, s, T, f), .lo = (lo_), .hi = (hi_), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_DOUBLE(n, s, T, f, lo_, hi_, fl, mv, help_, ...) \
    { CLI_O_(CLI_KIND_DOUBLE, n, s, T, f), .lo = (lo_), .hi = (hi_), .flags = (fl), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_STRING(n, s, T, f, mv, help_, ...) { CLI_O_(CLI_KIND_STRING, n, s, T, f), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_PATH(n, s, T, f, mv, help_, ...) { CLI_O_(CLI_KIND_PATH, n, s, T, f), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_CHOICE(n, T, f, ch, mv, help_, ...) \
    { CLI_O_(CLI_KIND_CHOICE, n, 0, T, f), .choices = (ch), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_STRINGS(n, T, f, mv, help_, ...) \
    { CLI_O_(CLI_KIND_STRINGS, n, 0, T, f), .flags = CLI_REPEAT, .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_KEYVAL(n, T, f, mv, help_, ...) \
    { CLI_O_(CLI_KIND_KEYVAL, n, 0, T, f), .flags = CLI_REPEAT, .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_LIST(n, T, f, mv, help_, ...) { CLI_O_(CLI_KIND_LIST, n, 0, T, f), .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_SECTION(title) { .kind = CLI_KIND_SECTION, .name = (title) }
#define CLI_GROUP(T, f, table, prefix_, mask_) \
    { .kind = CLI_KIND_GROUP, .offset = offsetof(T, f), .group = (table), .prefix = (prefix_), .mask = (mask_) }
/* a group with its own heading in --help (its table's SECTION entries are ignored) */
#define CLI_GROUP_TITLED(title, T, f, table, prefix_, mask_) \
    { .kind = CLI_KIND_GROUP, .name = (title), .offset = offsetof(T, f), .group = (table), \
      .prefix = (prefix_), .mask = (mask_) }
/* a group whose struct is the command's argument struct itself */
#define CLI_INCLUDE(table, mask_) { .kind = CLI_KIND_GROUP, .offset = 0, .group = (table), .mask = (mask_) }
#define CLI_CALLBACK(n, s, fn_, id_, mv, help_, ...) \
    { .kind = CLI_KIND_CALLBACK, .name = (n), .short_name = (s), .fn = (fn_), .id = (id_), \
      .metavar = (mv), .help = (help_), __VA_ARGS__ }
#define CLI_END_OPTIONS { .kind = CLI_KIND_END }
#define CLI_ARG(mv, T, f, fl, missing_, help_) \
    { .metavar = (mv), .offset = offsetof(T, f), .flags = (fl), .missing = (missing_), .help = (help_) }
#define CLI_END_ARGS { .metavar = NULL }

/* The output group every command shares: --json and -o/--output (FILE or DIR by the
 * mask); what the command writes is said in its own help (its epilog). */
typedef struct cli_output {
    const char *path;   /* -o; NULL: none */
    int json;           /* --json */
} cli_output;
extern const cli_option cli_output_table[];
#define CLI_OUTPUT_JSON 0x1u
#define CLI_OUTPUT_FILE 0x2u
#define CLI_OUTPUT_DIR  0x4u

struct gb_command;

/* Parse argv (argv[0] = the command's name) into args by the command's tables. An
 * option may come before or after the positionals; "--" ends the options; "--name=V"
 * and "-oV" forms are taken. 0, or the exit code with the message printed: 64 for a
 * usage error (unknown option with the nearest name, a missing value, a bad value
 * naming the option and the value, a non-repeatable option given twice, a missing or
 * extra positional), the callback's code otherwise. */
int cli_parse(const struct gb_command *cmd, int argc, char **argv, void *args);

/* The command's full help (usage line, description, grouped options, epilog). */
void cli_print_help(const struct gb_command *cmd, FILE *out);
/* A man page in roff (man(7)) for the program: the n commands cmds[] (the program's
 * table, gb_commands) with their options. */
void cli_print_man(FILE *out, const struct gb_command *const *cmds, size_t n);

/* Walk a command's options, groups expanded: fn gets each option with its full long
 * name ("worm-ppr", no dashes) and whether it is deprecated (an alias, with the
 * canonical name in `canonical`); stops at a non-zero return. For tests and tools. */
int cli_each_option(const struct gb_command *cmd,
                    int (*fn)(const cli_option *o, const char *name, const char *canonical, void *user),
                    void *user);

#endif
