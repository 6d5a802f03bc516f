/* `gearbench normalize`: a series of indices (over speeds or torques) divided by its
 * largest magnitude (docs/angle.md, paper Figs. 17-18, 21-22), from the command line or
 * from a column of a CSV file. */
#include "cli.h"

#include "gearbench/dsp.h"
#include "gearbench/output.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Divide a series of values (e.g. the mesh-order index of one channel over the\n"
    "speeds of a campaign) by its largest magnitude, as the paper's check 2 does, and\n"
    "print the normalised values, one per line, in the input order.\n";

static const char epilog[] =
    "output: --json prints {\"max_abs\": M, \"values\": [..], \"normalized\": [..]}.\n"
    "A negative value is a value, not an option (\"-1.5\").\n"
    "\n"
    "examples:\n"
    "  gearbench normalize 1.2 3.4 5.6\n"
    "  gearbench normalize --csv results/check2.csv --column index_exp --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, a value that is not a number or an unknown\n"
    "column, 65 all values zero or a bad CSV cell, 66 the CSV file cannot be read\n";

typedef struct normalize_args {
    const char *csv, *column;
    cli_output out;
    cli_strings values;
} normalize_args;

static const cli_option options[] = {
    CLI_PATH("csv", 0, normalize_args, csv, "FILE",
             "read the values from a CSV file with a header row (comma separated, fields may be "
             "double-quoted) ..."),
    CLI_STRING("column", 0, normalize_args, column, "NAME", "... from the column NAME; empty cells are an error"),
    CLI_GROUP(normalize_args, out, cli_output_table, "", CLI_OUTPUT_JSON),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("VALUE", normalize_args, values, CLI_MANY | CLI_OPTIONAL, NULL, "the values (numbers)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_normalize;

/* Split one CSV line in place into fields (RFC 4180 quoting, "" for a quote).
 * Returns the field count, or -1 on an unterminated quote. */
static int split_csv(char *line, char **fields, int max)
{
    int n = 0;
    char *p = line;
    for (;;) {
        if (n == max)
            return n;
        char *out = p, *start = p;
        if (*p == '"') {
            p++;
            for (;;) {
                if (*p == '\0')
                    return -1;
                if (*p == '"') {
                    if (p[1] == '"') {
                        *out++ = '"';
                        p += 2;
                        continue;
                    }
                    p++;
                    break;
                }
                *out++ = *p++;
            }
            while (*p != ',' && *p != '\0')
                p++; /* text after a closing quote is ignored */
        } else {
            while (*p != ',' && *p != '\0')
                *out++ = *p++;
        }
        char sep = *p;
        *out = '\0';
        fields[n++] = start;
        if (sep == '\0')
            return n;
        p++;
    }
}

static void chomp(char *s)
{
    size_t len = strlen(s);
    while (len > 0 && (s[len - 1] == '\n' || s[len - 1] == '\r'))
        s[--len] = '\0';
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t len = strlen(s);
    while (len > 0 && (s[len - 1] == ' ' || s[len - 1] == '\t'))
        s[--len] = '\0';
    return s;
}

enum { MAX_FIELDS = 4096 };

/* values of column `name`; the exit code on failure (printed) */
static int read_column(const char *path, const char *name, double **values, size_t *n)
{
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return cli_fail("normalize", GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    char *line = NULL;
    size_t cap = 0, count = 0, vcap = 0, lineno = 0;
    double *v = NULL;
    char **fields = malloc(MAX_FIELDS * sizeof *fields);
    int rc = 0, col = -1;
    if (fields == NULL) {
        rc = cli_fail("normalize", GB_ENOMEM, "out of memory");
        goto done;
    }
    while (getline(&line, &cap, f) >= 0) {
        lineno++;
        chomp(line);
        if (lineno == 1 && (unsigned char)line[0] == 0xEF && (unsigned char)line[1] == 0xBB &&
            (unsigned char)line[2] == 0xBF)
            memmove(line, line + 3, strlen(line + 3) + 1); /* UTF-8 byte order mark */
        if (col < 0 && lineno > 1)
            break;
        if (line[0] == '\0' && col >= 0)
            continue; /* blank line, e.g. at the end */
        int nf = split_csv(line, fields, MAX_FIELDS);
        if (nf < 0) {
            rc = cli_fail("normalize", GB_EDATA, "'%s' line %zu: unterminated quote", path, lineno);
            goto done;
        }
        if (col < 0) {
            for (int i = 0; i < nf; i++)
                if (strcmp(trim(fields[i]), name) == 0)
                    col = i;
            if (col < 0) {
                rc = cli_usage("normalize", "'%s' has no column '%s'", path, name);
                goto done;
            }
            continue;
        }
        if (col >= nf) {
            rc = cli_fail("normalize", GB_EDATA, "'%s' line %zu: no value in column '%s'", path, lineno, name);
            goto done;
        }
        char *cell = trim(fields[col]), *end;
        errno = 0;
        double x = strtod(cell, &end);
        if (cell[0] == '\0' || *end != '\0' || errno == ERANGE || !isfinite(x)) {
            rc = cli_fail("normalize", GB_EDATA, "'%s' line %zu: '%s' in column '%s' is not a number",
                          path, lineno, cell, name);
            goto done;
        }
        if (count == vcap) {
            vcap = vcap ? 2 * vcap : 64;
            double *nv = realloc(v, vcap * sizeof *nv);
            if (nv == NULL) {
                rc = cli_fail("normalize", GB_ENOMEM, "out of memory");
                goto done;
            }
            v = nv;
        }
        v[count++] = x;
    }
    if (ferror(f)) {
        rc = cli_fail("normalize", GB_EIO, "cannot read '%s': %s", path, strerror(errno));
        goto done;
    }
    if (col < 0) {
        rc = cli_fail("normalize", GB_EDATA, "'%s' is empty (no header row)", path);
        goto done;
    }
    if (count == 0) {
        rc = cli_fail("normalize", GB_EDATA, "'%s' has no values in column '%s'", path, name);
        goto done;
    }
done:
    free(fields);
    free(line);
    fclose(f);
    if (rc != 0) {
        free(v);
        return rc;
    }
    *values = v;
    *n = count;
    return 0;
}

static int run_normalize(int argc, char **argv)
{
    normalize_args a = { .csv = NULL };
    int prc = cli_parse(&gb_cmd_normalize, argc, argv, &a);
    if (prc != 0) {
        cli_strings_free(&a.values);
        return prc < 0 ? 0 : prc;
    }
    const char *csv = a.csv, *column = a.column;
    int json = a.out.json;
    size_t n = 0;
    double *v = malloc((a.values.n > 0 ? a.values.n : 1) * sizeof *v);
    if (v == NULL) {
        cli_strings_free(&a.values);
        return cli_fail("normalize", GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < a.values.n; i++, n++)
        if (cli_parse_double("value", a.values.v[i], -INFINITY, INFINITY, &v[n]) != GB_OK) {
            int rc = cli_usage("normalize", "'%s' is not a number", a.values.v[i]);
            free(v);
            cli_strings_free(&a.values);
            return rc;
        }
    cli_strings_free(&a.values);
    if ((csv == NULL) != (column == NULL)) {
        free(v);
        return cli_usage("normalize", "--csv and --column go together");
    }
    if (csv != NULL && n > 0) {
        free(v);
        return cli_usage("normalize", "give values or --csv, not both");
    }
    if (csv == NULL && n == 0) {
        free(v);
        return cli_usage("normalize", "no values given");
    }
    if (csv != NULL) {
        free(v);
        v = NULL;
        int rc = read_column(csv, column, &v, &n);
        if (rc != 0)
            return rc;
    }
    double *out = malloc(n * sizeof *out);
    if (out == NULL) {
        free(v);
        return cli_fail("normalize", GB_ENOMEM, "out of memory");
    }
    int rc = gb_normalize_max(v, n, out);
    if (rc != GB_OK) {
        rc = cli_fail("normalize", rc, NULL);
    } else if (json) {
        double mx = 0.0;
        for (size_t i = 0; i < n; i++)
            mx = fmax(mx, fabs(v[i]));
        json_t *doc = json_object();
        json_t *jv = gb_json_doubles(v, n), *jo = gb_json_doubles(out, n);
        if (doc == NULL || jv == NULL || jo == NULL) {
            json_decref(doc);
            json_decref(jv);
            json_decref(jo);
            doc = NULL;
        } else {
            gb_json_set(doc, "max_abs", json_real(mx));
            gb_json_set(doc, "values", jv);
            gb_json_set(doc, "normalized", jo);
        }
        rc = cli_print_json("normalize", doc);
    } else {
        for (size_t i = 0; i < n; i++)
            printf("%.17g\n", out[i]);
        rc = cli_finish_stdout("normalize");
    }
    free(out);
    free(v);
    return rc;
}

const gb_command gb_cmd_normalize = {
    .name = "normalize", .summary = "divide a series of indices by its maximum",
    .synopsis = "VALUE... [--json]\n--csv FILE --column NAME [--json]", .description = description,
    .options = options, .positionals = positionals, .epilog = epilog, .flags = CLI_CMD_NUMBERS,
    .run = run_normalize };
