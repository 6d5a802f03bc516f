/* Shared plumbing of the subcommands: errors and exit codes, strict number parsing,
 * reading inputs, JSON on stdout, the progress bar. */
#include "cli.h"

#include "gearbench/model.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

int cli_fail(const char *cmd, int code, const char *fmt, ...)
{
    fprintf(stderr, "gearbench %s: ", cmd);
    if (fmt != NULL) {
        va_list ap;
        va_start(ap, fmt);
        vfprintf(stderr, fmt, ap);
        va_end(ap);
    } else {
        fputs(gb_error_message(), stderr);
    }
    fputc('\n', stderr);
    return gb_exit_code(code);
}

int cli_usage(const char *cmd, const char *fmt, ...)
{
    fprintf(stderr, "gearbench %s: ", cmd);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\ntry 'gearbench %s --help'\n", cmd);
    return 64;
}

int cli_parse_int(const char *opt, const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (s[0] == '\0' || *end != '\0' || errno != 0 || v < lo || v > hi)
        return gb_error_set(GB_EINVAL, "%s: '%s' is not an integer in [%ld, %ld]", opt, s, lo, hi);
    *out = v;
    return GB_OK;
}

int cli_parse_double(const char *opt, const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (s[0] == '\0' || *end != '\0' || errno != 0 || !isfinite(v) || v < lo || v > hi)
        return gb_error_set(GB_EINVAL, "%s: '%s' is not a number in [%g, %g]", opt, s, lo, hi);
    *out = v;
    return GB_OK;
}

int cli_split_list(const char *opt, const char *s, char ***items, size_t *n)
{
    size_t cap = 1;
    for (const char *p = s; *p; p++)
        cap += *p == ',';
    char **list = calloc(cap + 1, sizeof *list);
    if (list == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t k = 0;
    const char *start = s;
    for (;;) {
        const char *comma = strchr(start, ',');
        size_t len = comma ? (size_t)(comma - start) : strlen(start);
        if (len == 0) {
            cli_free_list(list);
            return gb_error_set(GB_EINVAL, "%s: empty item in '%s'", opt, s);
        }
        list[k] = strndup(start, len);
        if (list[k] == NULL) {
            cli_free_list(list);
            return gb_error_set(GB_ENOMEM, "out of memory");
        }
        k++;
        if (comma == NULL)
            break;
        start = comma + 1;
    }
    *items = list;
    *n = k;
    return GB_OK;
}

void cli_free_list(char **items)
{
    if (items == NULL)
        return;
    for (char **p = items; *p; p++)
        free(*p);
    free(items);
}

gb_recording *cli_read_recording(const char *cmd, const char *path, const char *names,
                                 const char *const *channels, size_t n_channels, int *exit_code)
{
    gb_read_options opt = { .format = GB_FORMAT_AUTO, .names = names,
                            .channels = channels, .n_channels = n_channels };
    gb_recording *rec = gb_recording_read(path, &opt);
    if (rec == NULL)
        *exit_code = cli_fail(cmd, gb_error_code(), NULL);
    return rec;
}

int cli_finish_stdout(const char *cmd)
{
    if (fflush(stdout) != 0 || ferror(stdout))
        return cli_fail(cmd, GB_EIO, "cannot write to standard output: %s", strerror(errno));
    return 0;
}

int cli_print_json(const char *cmd, json_t *doc)
{
    if (doc == NULL)
        return cli_fail(cmd, GB_ENOMEM, "out of memory");
    int rc = json_dumpf(doc, stdout, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    json_decref(doc);
    if (rc != 0)
        return cli_fail(cmd, GB_EIO, "cannot write to standard output");
    fputc('\n', stdout);
    return cli_finish_stdout(cmd);
}

gb_format cli_output_format(const char *path)
{
    return gb_recording_format_for_path(path);
}

int cli_output_streams(const char *path, gb_format format)
{
    (void)path;
    return format == GB_FORMAT_HDF5 || format == GB_FORMAT_CSV || format == GB_FORMAT_MAT ||
           format == GB_FORMAT_TDMS || format == GB_FORMAT_UFF58 || format == GB_FORMAT_SNDFILE;
}

int cli_progress(double fraction, void *user)
{
    static int tty = -1;
    if (tty < 0)
        tty = isatty(STDERR_FILENO) && getenv("GB_NO_PROGRESS") == NULL;
    if (!tty)
        return 0;
    const char *label = user ? (const char *)user : "";
    int width = 40, done = (int)(fraction * width + 0.5);
    if (done < 0) done = 0;
    if (done > width) done = width;
    fprintf(stderr, "\r%-12.12s [%.*s%*s] %3.0f%%", label, done,
            "########################################", width - done, "", fraction * 100.0);
    if (fraction >= 1.0)
        fputs("\r\033[K", stderr);
    fflush(stderr);
    return 0;
}

static size_t edit_distance(const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b);
    if (na > 63 || nb > 63)
        return (size_t)-1;
    size_t row[64];
    for (size_t j = 0; j <= nb; j++)
        row[j] = j;
    for (size_t i = 1; i <= na; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= nb; j++) {
            size_t up = row[j];
            size_t best = diag + (a[i - 1] != b[j - 1]);
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            if (up + 1 < best) best = up + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[nb];
}

const char *cli_suggest(const char *word, const char *const *candidates, size_t n)
{
    const char *best = NULL;
    size_t best_d = (size_t)-1, len = strlen(word);
    size_t limit = len / 3 > 2 ? len / 3 : 2;
    for (size_t i = 0; i < n; i++) {
        const char *c = candidates[i];
        if (c == NULL)
            continue;
        size_t d = edit_distance(word, c), lc = strlen(c);
        /* an old or shortened spelling: one a prefix of the other */
        size_t shorter = len < lc ? len : lc;
        if (shorter >= 3 && strncmp(word, c, shorter) == 0 && d > limit)
            d = limit;
        if (d <= limit && d < best_d) {
            best = c;
            best_d = d;
        }
    }
    return best;
}

const char *cli_param_hint(const char *assignment)
{
    static _Thread_local char hint[160];
    char key[128];
    const char *eq = strchr(assignment, '=');
    size_t len = eq ? (size_t)(eq - assignment) : strlen(assignment);
    while (len > 0 && (assignment[len - 1] == ' ' || assignment[len - 1] == '\t'))
        len--;
    const char *k = assignment;
    while (len > 0 && (*k == ' ' || *k == '\t')) {
        k++;
        len--;
    }
    if (len == 0 || len >= sizeof key)
        return "";
    memcpy(key, k, len);
    key[len] = '\0';
    size_t n = gb_params_key_count();
    const char **names = malloc(n * sizeof *names);
    if (names == NULL)
        return "";
    for (size_t i = 0; i < n; i++) {
        names[i] = gb_params_key_name(i);
        if (strcmp(names[i], key) == 0) {   /* a known key: its value was wrong */
            free(names);
            return "";
        }
    }
    const char *s = cli_suggest(key, names, n);
    free(names);
    if (s == NULL)
        return "";
    snprintf(hint, sizeof hint, ": did you mean %s?", s);
    return hint;
}
