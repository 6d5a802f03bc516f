/* The CLI's table-driven option layer (cli/options.h, docs/cli.md): parsing each kind
 * of option, the value checks and their messages, did-you-mean, deprecated aliases,
 * shared groups with prefixes and masks, positionals, the generated --help and the
 * man page. Messages are captured from stderr and compared exactly. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "cli.h"
#include "model_options.h"
#include "options.h"
#include "tach_cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct demo_args {
    int json, falling;
    long spr;
    size_t blocks;
    double tol;
    const char *name, *path, *rec;
    int method;
    cli_strings sets, units;
    cli_list channels;
    long shard_i, shard_n;
    cli_strings rest;
    tach_cli worm;
    cli_model_options mo;
} demo_args;

static const char *const methods[] = {"sinc", "linear", "edge-list", NULL};

static int shard_cb(void *base, const cli_option *o, const char *name, const char *arg)
{
    demo_args *a = base;
    if (sscanf(arg, "%ld/%ld", &a->shard_i, &a->shard_n) != 2)
        return gb_error_set(GB_EINVAL, "%s: '%s' is not I/N", name, arg);
    return GB_OK;
}

static const cli_option demo_options[] = {
    CLI_FLAG("json", 0, demo_args, json, "print JSON"),
    CLI_FLAG_VALUE("falling", demo_args, falling, 1, "falling edges"),
    CLI_INT("samples-per-rev", 0, demo_args, spr, 4, INFINITY, CLI_EVEN, "S", "samples per revolution",
            .aliases = "spr|samples"),
    CLI_SIZE("blocks", 'b', demo_args, blocks, 1, 64, "N", "blocks"),
    CLI_DOUBLE("tolerance", 0, demo_args, tol, 0.0, 0.5, CLI_LO_OPEN | CLI_HI_OPEN, "F", "tolerance"),
    CLI_STRING("name", 0, demo_args, name, "NAME", "a name"),
    CLI_PATH("output", 'o', demo_args, path, "FILE", "output file"),
    CLI_CHOICE("method", demo_args, method, methods, "M", "edge method"),
    CLI_KEYVAL("set", demo_args, sets, "SECTION.KEY=VALUE", "override"),
    CLI_STRINGS("unit-any", demo_args, units, "U", "any strings"),
    CLI_LIST("channels", demo_args, channels, "a,b", "channels"),
    CLI_CALLBACK("shard", 0, shard_cb, 0, "I/N", "shard"),
    CLI_SECTION("the worm tach"),
    CLI_GROUP(demo_args, worm, tach_cli_table, "worm-", (1u << TO_TACH) | (1u << TO_PPR) | (1u << TO_REPAIR)),
    CLI_GROUP(demo_args, mo, cli_model_table, "", 0),
    CLI_END_OPTIONS
};
static const cli_positional demo_pos[] = {
    CLI_ARG("REC", demo_args, rec, 0, "no recording given", "the recording"),
    CLI_END_ARGS
};
static const cli_positional many_pos[] = {
    CLI_ARG("VALUE", demo_args, rest, CLI_MANY, NULL, "values"),
    CLI_END_ARGS
};

static const gb_command demo = {
    .name = "demo", .summary = "a test command", .description = "A command for the tests.\n",
    .options = demo_options, .positionals = demo_pos, .epilog = "example:\n  gearbench demo x\n",
};
static const gb_command numbers = {
    .name = "numbers", .summary = "numbers", .options = demo_options, .positionals = many_pos,
    .flags = CLI_CMD_NUMBERS,
};

static void demo_init(demo_args *a)
{
    memset(a, 0, sizeof *a);
    a->spr = 1024;
    a->method = -1;
    tach_cli_init(&a->worm, "worm-");
    cli_model_options_init(&a->mo);
}

static void demo_free(demo_args *a)
{
    cli_strings_free(&a->sets);
    cli_strings_free(&a->units);
    cli_strings_free(&a->rest);
    cli_list_free(&a->channels);
    cli_model_options_free(&a->mo);
}

/* cli_parse on a NULL-terminated list of words, stderr captured into err */
static char err[4096];
static int parse_words(const gb_command *cmd, demo_args *a, ...)
{
    char *argv[64];
    int argc = 0;
    argv[argc++] = (char *)cmd->name;
    va_list ap;
    va_start(ap, a);
    for (char *w; (w = va_arg(ap, char *)) != NULL && argc < 63;)
        argv[argc++] = w;
    va_end(ap);
    argv[argc] = NULL;
    fflush(stderr);
    int saved = dup(STDERR_FILENO);
    FILE *tmp = tmpfile();
    assert_non_null(tmp);
    dup2(fileno(tmp), STDERR_FILENO);
    int rc = cli_parse(cmd, argc, argv, a);
    fflush(stderr);
    dup2(saved, STDERR_FILENO);
    close(saved);
    rewind(tmp);
    size_t n = fread(err, 1, sizeof err - 1, tmp);
    err[n] = '\0';
    fclose(tmp);
    return rc;
}

#define PARSE(cmd, a, ...) parse_words(cmd, a, __VA_ARGS__, (char *)NULL)

/* the first line of the captured stderr */
static const char *first_line(void)
{
    static char line[1024];
    size_t n = strcspn(err, "\n");
    snprintf(line, sizeof line, "%.*s", (int)n, err);
    return line;
}

static void test_every_kind(void **state)
{
    (void)state;
    demo_args a;
    demo_init(&a);
    int rc = PARSE(&demo, &a, "--json", "rec.h5", "--falling", "--samples-per-rev", "256",
                   "-b", "8", "--tolerance=0.25", "--name", "x y", "-oout.h5", "--method", "linear",
                   "--set", "a.b=1", "--set", "c.d=2", "--unit-any", "u1", "--unit-any", "u2",
                   "--channels", "p,q,r", "--shard", "2/3", "--worm-tach", "tw", "--worm-ppr", "25",
                   "--worm-repair-pulses", "--speed-rpm", "1800");
    assert_int_equal(rc, 0);
    assert_string_equal(err, "");
    assert_int_equal(a.json, 1);
    assert_int_equal(a.falling, 1);
    assert_int_equal(a.spr, 256);
    assert_int_equal(a.blocks, 8);
    assert_true(a.tol == 0.25);
    assert_string_equal(a.name, "x y");
    assert_string_equal(a.path, "out.h5");
    assert_int_equal(a.method, 1);
    assert_int_equal(a.sets.n, 2);
    assert_string_equal(a.sets.v[1], "c.d=2");
    assert_int_equal(a.units.n, 2);
    assert_int_equal(a.channels.n, 3);
    assert_string_equal(a.channels.items[2], "r");
    assert_null(a.channels.items[3]);
    assert_int_equal(a.shard_i, 2);
    assert_int_equal(a.shard_n, 3);
    assert_string_equal(a.rec, "rec.h5");
    /* the group: fields and the "given" bits, under the prefixed names */
    assert_string_equal(a.worm.channel, "tw");
    assert_int_equal(a.worm.ppr, 25);
    assert_int_equal(a.worm.repair, 1);
    assert_true(a.worm.set & (1u << TO_PPR));
    assert_true(a.worm.set & (1u << TO_REPAIR));
    assert_false(a.worm.set & (1u << TO_THRESHOLD));
    assert_true(fabs(a.mo.speed_rpm - 1800.0) < 1e-12);
    assert_true(isnan(a.mo.torque_nm));
    demo_free(&a);
}

static void test_end_of_options_and_numbers(void **state)
{
    (void)state;
    demo_args a;
    demo_init(&a);
    /* after "--" a word like an option is an argument */
    assert_int_equal(PARSE(&demo, &a, "--", "--json"), 0);
    assert_string_equal(a.rec, "--json");
    assert_int_equal(a.json, 0);
    demo_free(&a);
    /* a command taking numbers: "-1.5" is a value, "-x" still an option */
    demo_init(&a);
    assert_int_equal(PARSE(&numbers, &a, "1", "-1.5", "--json", "-2e3"), 0);
    assert_int_equal(a.rest.n, 3);
    assert_string_equal(a.rest.v[1], "-1.5");
    assert_string_equal(a.rest.v[2], "-2e3");
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&numbers, &a, "1", "-x"), 64);
    assert_string_equal(first_line(), "gearbench numbers: unknown option '-x'");
    demo_free(&a);
    /* the value of an option may look like an option or a negative number */
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "r", "--name", "--json", "--tolerance", "-0.5"), 64);
    assert_string_equal(a.name, "--json");
    assert_int_equal(a.json, 0);
    assert_string_equal(first_line(), "gearbench demo: --tolerance: '-0.5' is not a number in (0, 0.5)");
    demo_free(&a);
}

/* each bad value: exit 64 and the message naming the option and the value */
static void expect_usage(const char *opt, const char *value, const char *message)
{
    demo_args a;
    demo_init(&a);
    int rc = PARSE(&demo, &a, "rec", opt, value);
    assert_int_equal(rc, 64);
    char want[512];
    snprintf(want, sizeof want, "gearbench demo: %s", message);
    assert_string_equal(first_line(), want);
    assert_non_null(strstr(err, "try 'gearbench demo --help'"));
    demo_free(&a);
}

static void test_value_checks(void **state)
{
    (void)state;
    expect_usage("--samples-per-rev", "3", "--samples-per-rev: '3' is not an even integer >= 4");
    expect_usage("--samples-per-rev", "1023", "--samples-per-rev: '1023' is odd (not an even integer >= 4)");
    expect_usage("--samples-per-rev", "2", "--samples-per-rev: '2' is not an even integer >= 4");
    expect_usage("--samples-per-rev", "12x", "--samples-per-rev: '12x' is not an even integer >= 4");
    expect_usage("--samples-per-rev", "", "--samples-per-rev: '' is not an even integer >= 4");
    expect_usage("--samples-per-rev", "99999999999999999999999",
                 "--samples-per-rev: '99999999999999999999999' is not an even integer >= 4");
    expect_usage("--blocks", "0", "--blocks: '0' is not an integer in [1, 64]");
    expect_usage("--blocks", "-3", "--blocks: '-3' is not an integer in [1, 64]");
    expect_usage("--tolerance", "0.5", "--tolerance: '0.5' is not a number in (0, 0.5)");
    expect_usage("--tolerance", "0", "--tolerance: '0' is not a number in (0, 0.5)");
    expect_usage("--tolerance", "nan", "--tolerance: 'nan' is not a number in (0, 0.5)");
    expect_usage("--tolerance", "1e999", "--tolerance: '1e999' is not a number in (0, 0.5)");
    expect_usage("--method", "cubic", "--method: 'cubic' is not sinc, linear or edge-list");
    expect_usage("--set", "a.b", "--set: 'a.b' is not SECTION.KEY=VALUE");
    expect_usage("--set", "=1", "--set: '=1' is not SECTION.KEY=VALUE");
    expect_usage("--channels", "a,,b", "--channels: empty item in 'a,,b'");
    expect_usage("--output", "", "--output: an empty file name");
    expect_usage("--shard", "x", "--shard: 'x' is not I/N");
    expect_usage("--worm-ppr", "0", "--worm-ppr: '0' is not an integer in [1, 1000000]");
    expect_usage("--speed-rpm", "fast", "--speed-rpm: 'fast' is not a number");
}

static void test_model_range_is_config(void **state)
{
    (void)state;
    demo_args a;
    demo_init(&a);
    /* a number outside the parameter's physical range: bad configuration, 78 */
    assert_int_equal(PARSE(&demo, &a, "rec", "--speed-rpm", "40000"), 78);
    const char *want = "gearbench demo: --speed-rpm: operation.worm_speed_rpm = 40000 rpm "
                       "is outside [0, 30000] rpm";
    assert_true(strncmp(first_line(), want, strlen(want)) == 0);
    demo_free(&a);
}

static void test_usage_errors(void **state)
{
    (void)state;
    demo_args a;
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--samples-per-rev"), 64);
    assert_string_equal(first_line(), "gearbench demo: option '--samples-per-rev' needs a value");
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--json=yes"), 64);
    assert_string_equal(first_line(), "gearbench demo: option '--json' takes no value");
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--name", "a", "--name", "b"), 64);
    assert_string_equal(first_line(), "gearbench demo: option '--name' given twice (it takes one value)");
    demo_free(&a);
    /* an alias is the same option */
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--spr", "8", "--samples-per-rev", "16"), 64);
    assert_string_equal(first_line(),
                        "gearbench demo: option '--samples-per-rev' given twice (it takes one value)");
    demo_free(&a);
    /* a flag given twice means the same */
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--json", "--json"), 0);
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "--json"), 64);
    assert_string_equal(first_line(), "gearbench demo: no recording given");
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "a", "b"), 64);
    assert_string_equal(first_line(), "gearbench demo: one REC only ('b' is extra)");
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&numbers, &a, "--json"), 64);
    assert_string_equal(first_line(), "gearbench numbers: no VALUE given");
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "-z"), 64);
    assert_string_equal(first_line(), "gearbench demo: unknown option '-z'");
    demo_free(&a);
}

static void test_did_you_mean(void **state)
{
    (void)state;
    demo_args a;
    struct { const char *typed, *line; } cases[] = {
        {"--sampels-per-rev", "unknown option '--sampels-per-rev': did you mean --samples-per-rev?"},
        {"--jsn", "unknown option '--jsn': did you mean --json?"},
        {"--worm-pp", "unknown option '--worm-pp': did you mean --worm-ppr?"},
        /* an option of the group left out by the mask is not offered */
        {"--worm-threshold", "unknown option '--worm-threshold'"},
        /* a misspelt alias suggests the option's own name */
        {"--sampls", "unknown option '--sampls': did you mean --samples-per-rev?"},
        {"--helpp", "unknown option '--helpp': did you mean --help?"},
        {"--zzzzzz", "unknown option '--zzzzzz'"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        demo_init(&a);
        assert_int_equal(PARSE(&demo, &a, "rec", cases[i].typed, "1"), 64);
        char want[256];
        snprintf(want, sizeof want, "gearbench demo: %s", cases[i].line);
        assert_string_equal(first_line(), want);
        demo_free(&a);
    }
    /* the suggestion function itself */
    const char *names[] = {"tach", "edges", "angle", "repair-pulses"};
    assert_string_equal(cli_suggest("repair", names, 4), "repair-pulses");
    assert_string_equal(cli_suggest("egdes", names, 4), "edges");
    assert_null(cli_suggest("frobnicate", names, 4));
}

static void test_aliases(void **state)
{
    (void)state;
    demo_args a;
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--spr", "64"), 0);
    assert_int_equal(a.spr, 64);
    demo_free(&a);
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--samples=32"), 0);
    assert_int_equal(a.spr, 32);
    demo_free(&a);
    /* an alias's bad value is reported under the option's name */
    demo_init(&a);
    assert_int_equal(PARSE(&demo, &a, "rec", "--spr", "5"), 64);
    assert_string_equal(first_line(), "gearbench demo: --samples-per-rev: '5' is odd (not an even integer >= 4)");
    demo_free(&a);
}

/* every option name of a command, for the table walks */
typedef struct names_seen {
    char all[4096];
    int deprecated;
} names_seen;

static int collect(const cli_option *o, const char *name, const char *canonical, void *user)
{
    names_seen *s = user;
    strncat(s->all, " ", sizeof s->all - strlen(s->all) - 1);
    strncat(s->all, name, sizeof s->all - strlen(s->all) - 1);
    strncat(s->all, " ", sizeof s->all - strlen(s->all) - 1);
    s->deprecated += canonical != NULL;
    return 0;
}

static void test_groups_in_real_commands(void **state)
{
    (void)state;
    const gb_command *te = cli_find_command("te");
    assert_non_null(te);
    names_seen s = { .all = "" };
    assert_int_equal(cli_each_option(te, collect, &s), 0);
    /* the tach group twice with prefixes, once unprefixed with its shared subset */
    assert_non_null(strstr(s.all, " worm-ppr "));
    assert_non_null(strstr(s.all, " gear-ppr "));
    assert_non_null(strstr(s.all, " worm-tape-correction "));
    assert_non_null(strstr(s.all, " repair-pulses "));
    assert_null(strstr(s.all, " ppr "));
    assert_null(strstr(s.all, " tach "));
    assert_null(strstr(s.all, " tape-correction "));
    /* the model group's --params and --set only; the recording group whole */
    assert_non_null(strstr(s.all, " params "));
    assert_null(strstr(s.all, " speed-rpm "));
    assert_non_null(strstr(s.all, " unit "));
    /* the renamed option and its old name */
    assert_non_null(strstr(s.all, " worm-tape-calibration "));
    assert_non_null(strstr(s.all, " tape-calibration "));
    assert_int_equal(s.deprecated, 1);
    /* every command: the same shared names */
    for (size_t i = 0; i < gb_command_count; i++) {
        names_seen c = { .all = "" };
        assert_int_equal(cli_each_option(gb_commands[i], collect, &c), 0);
        assert_non_null(gb_commands[i]->options);
        if (strstr(c.all, " speed-rpm ") != NULL) {
            assert_non_null(strstr(c.all, " params "));
            assert_non_null(strstr(c.all, " set "));
            assert_non_null(strstr(c.all, " torque-nm "));
        }
        if (strstr(c.all, " tach ") != NULL) {
            assert_non_null(strstr(c.all, " repair-pulses "));
            assert_non_null(strstr(c.all, " from "));
            assert_non_null(strstr(c.all, " unit "));
        }
    }
}

static char *capture(void (*fn)(const gb_command *, FILE *), const gb_command *cmd)
{
    char *buf = NULL;
    size_t size = 0;
    FILE *m = open_memstream(&buf, &size);
    assert_non_null(m);
    if (fn != NULL)
        fn(cmd, m);
    else
        cli_print_man(m, gb_commands, gb_command_count);
    fclose(m);
    return buf;
}

static void test_help_generation(void **state)
{
    (void)state;
    char *h = capture(cli_print_help, &demo);
    assert_true(strncmp(h, "usage: gearbench demo REC [options]\n\nA command for the tests.\n", 62) == 0);
    assert_non_null(strstr(h, "\narguments:\n  REC                    the recording\n"));
    assert_non_null(strstr(h, "\noptions:\n  --json                 print JSON\n"));
    assert_non_null(strstr(h, "  --samples-per-rev S    samples per revolution; values >= 4, even\n"));
    assert_non_null(strstr(h, "  --spr                  deprecated: the old name of --samples-per-rev\n"));
    assert_non_null(strstr(h, "  --samples              deprecated: the old name of --samples-per-rev\n"));
    assert_non_null(strstr(h, "  -b, --blocks N         blocks; values in [1, 64]\n"));
    assert_non_null(strstr(h, "  --tolerance F          tolerance; values in (0, 0.5)\n"));
    assert_non_null(strstr(h, "  -o, --output FILE      output file\n"));
    /* a long left column puts the help on the next line */
    assert_non_null(strstr(h, "  --set SECTION.KEY=VALUE\n                         override\n"));
    /* the group under its heading, with the prefix and the mask */
    assert_non_null(strstr(h, "\nthe tach (docs/tach.md):\n  --worm-tach CH         the tach channel"));
    assert_null(strstr(h, "--worm-threshold"));
    assert_non_null(strstr(h, "\nmodel options (docs/model.md):\n  --params FILE"));
    assert_non_null(strstr(h, "  -h, --help             this text\n\nexample:\n  gearbench demo x\n"));
    /* wrapped at 79 columns */
    for (char *line = h; *line;) {
        size_t n = strcspn(line, "\n");
        assert_true(n <= 79);
        line += n + (line[n] == '\n');
    }
    free(h);
    /* --help in argv prints it and asks the caller to stop (-1) */
    demo_args a;
    demo_init(&a);
    fflush(stdout);
    int saved = dup(STDOUT_FILENO);
    FILE *tmp = tmpfile();
    dup2(fileno(tmp), STDOUT_FILENO);
    int rc = cli_parse(&demo, 2, (char *[]){"demo", "--help", NULL}, &a);
    fflush(stdout);
    dup2(saved, STDOUT_FILENO);
    close(saved);
    fclose(tmp);
    assert_int_equal(rc, -1);
    demo_free(&a);
}

static void test_help_of_every_command(void **state)
{
    (void)state;
    for (size_t i = 0; i < gb_command_count; i++) {
        const gb_command *cmd = gb_commands[i];
        char *h = capture(cli_print_help, cmd);
        char want[64];
        snprintf(want, sizeof want, "usage: gearbench %s ", cmd->name);
        assert_true(strncmp(h, want, strlen(want)) == 0);
        names_seen s = { .all = "" };
        cli_each_option(cmd, collect, &s);
        /* every option of the table is listed as --NAME */
        for (char *p = s.all; *p;) {
            while (*p == ' ')
                p++;
            size_t n = strcspn(p, " ");
            if (n == 0)
                break;
            char opt[80];
            snprintf(opt, sizeof opt, "  --%.*s", (int)n, p);
            char opt2[84];
            snprintf(opt2, sizeof opt2, ", --%.*s", (int)n, p);
            assert_true(strstr(h, opt) != NULL || strstr(h, opt2) != NULL);
            p += n;
        }
        free(h);
    }
}

static void test_man_page(void **state)
{
    (void)state;
    char *m = capture(NULL, NULL);
    assert_true(strncmp(m, ".\\\" generated", 13) == 0);
    assert_non_null(strstr(m, "\n.TH GEARBENCH 1 "));
    assert_non_null(strstr(m, "\n.SH NAME\ngearbench \\- "));
    assert_non_null(strstr(m, "\n.SH SYNOPSIS\n"));
    assert_non_null(strstr(m, "\n.SH \"EXIT STATUS\"\n"));
    for (size_t i = 0; i < gb_command_count; i++) {
        char want[64];
        snprintf(want, sizeof want, "\n.SS \"gearbench %s\"\n", gb_commands[i]->name);
        assert_non_null(strstr(m, want));
    }
    assert_non_null(strstr(m, "\n.BI \\-\\-worm\\-ppr \" N\"\n"));
    assert_non_null(strstr(m, "\n.B \\-\\-worm\\-repair\\-pulses\n"));
    assert_non_null(strstr(m, "\n.B \\-\\-tape\\-calibration\ndeprecated: the old name of\n"));
    /* no line starts with a quote, and a dot starts a comment or a man(7) request */
    static const char *const requests[] = {"TH", "SH", "SS", "PP", "TP", "B", "I", "BI", "BR", "RI",
                                           "br", "nf", "fi", "PD", NULL};
    for (char *line = m; *line;) {
        size_t n = strcspn(line, "\n");
        assert_false(line[0] == '\'');
        if (line[0] == '.' && line[1] != '\\') {
            size_t r = strcspn(line + 1, " \n");
            int known = 0;
            for (size_t k = 0; requests[k] != NULL; k++)
                known |= strlen(requests[k]) == r && strncmp(line + 1, requests[k], r) == 0;
            if (!known)
                fail_msg("not a man(7) request: %.*s", (int)n, line);
        }
        line += n + (line[n] == '\n');
    }
    free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_kind),
        cmocka_unit_test(test_end_of_options_and_numbers),
        cmocka_unit_test(test_value_checks),
        cmocka_unit_test(test_model_range_is_config),
        cmocka_unit_test(test_usage_errors),
        cmocka_unit_test(test_did_you_mean),
        cmocka_unit_test(test_aliases),
        cmocka_unit_test(test_groups_in_real_commands),
        cmocka_unit_test(test_help_generation),
        cmocka_unit_test(test_help_of_every_command),
        cmocka_unit_test(test_man_page),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
