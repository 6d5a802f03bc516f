/* gearbench: one subcommand per processing step (README.md). This file only
 * dispatches: --help, --version, --man, `help SUB`, `SUB --help` (generated from the
 * command's option table, options.h), then SUB's own run. */
#include "cli.h"
#include "gearbench/output.h"
#include "gearbench/version.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>

/* SIGINT/SIGTERM/SIGHUP: remove the temporary output folders, then die of the signal
 * as before (docs/robustness.md, "Outputs and faults"). */
static void on_signal(int sig)
{
    gb_output_dir_cleanup_signal();
    signal(sig, SIG_DFL);
    raise(sig);
}

static void install_handlers(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++) {
        struct sigaction sa, old;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigemptyset(&sa.sa_mask);
        /* an ignored signal (nohup) stays ignored */
        if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler != SIG_IGN)
            sigaction(sigs[i], &sa, NULL);
    }
}

static void print_overview(FILE *out)
{
    fprintf(out, "usage: gearbench SUBCOMMAND [options]\n"
                 "       gearbench help SUBCOMMAND | --help | --version | --man\n\n"
                 "Gear test-bench processing and worm gear LP model validation.\n\n"
                 "subcommands:\n");
    for (size_t i = 0; i < gb_command_count; i++)
        fprintf(out, "  %-14s %s\n", gb_commands[i]->name, gb_commands[i]->summary);
    fprintf(out, "\nexit codes: 0 ok, 1 validation failed its tolerances, 64 usage, 65 bad data,\n"
                 "66 cannot open input, 73 cannot create output, 74 I/O error, 75 output folder busy,\n"
                 "78 bad configuration, 130 cancelled\n"
                 "\n'gearbench SUBCOMMAND --help' lists its options; 'gearbench --man' prints the\n"
                 "manual page (roff). Options are exact; a misspelt one gets the nearest name.\n");
}

static int print_usage(const gb_command *cmd)
{
    cli_print_help(cmd, stdout);
    return cli_finish_stdout(cmd->name);
}

/* "unknown subcommand 'x'", with the nearest name when there is one: 64 */
static int unknown_command(const char *name)
{
    const char *names[64];
    size_t n = 0;
    for (size_t i = 0; i < gb_command_count && n < 64; i++)
        names[n++] = gb_commands[i]->name;
    const char *s = cli_suggest(name, names, n);
    if (s != NULL)
        fprintf(stderr, "gearbench: unknown subcommand '%s': did you mean '%s'? see 'gearbench --help'\n",
                name, s);
    else
        fprintf(stderr, "gearbench: unknown subcommand '%s'; see 'gearbench --help'\n", name);
    return 64;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_overview(stderr);
        return 64;
    }
    const char *sub = argv[1];
    if (strcmp(sub, "--help") == 0 || strcmp(sub, "-h") == 0) {
        print_overview(stdout);
        return cli_finish_stdout("--help");
    }
    if (strcmp(sub, "--version") == 0) {
        printf("gearbench %s\n", gb_version());   /* the library linked */
        return cli_finish_stdout("--version");
    }
    if (strcmp(sub, "--man") == 0 || (strcmp(sub, "help") == 0 && argc >= 3 && strcmp(argv[2], "--man") == 0)) {
        cli_print_man(stdout, gb_commands, gb_command_count);
        return cli_finish_stdout("--man");
    }
    if (strcmp(sub, "help") == 0) {
        if (argc < 3) {
            print_overview(stdout);
            return cli_finish_stdout("help");
        }
        const gb_command *cmd = cli_find_command(argv[2]);
        if (cmd == NULL)
            return unknown_command(argv[2]);
        return print_usage(cmd);
    }
    const gb_command *cmd = cli_find_command(sub);
    if (cmd == NULL)
        return unknown_command(sub);
    for (int i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0)
            break;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0)
            return print_usage(cmd);
    }
    install_handlers();
    return cmd->run(argc - 1, argv + 1);
}
