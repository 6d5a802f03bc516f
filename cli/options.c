/* The table-driven option layer (options.h, docs/cli.md): the parse, the generated
 * --help and the man page. */
#include "options.h"
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void cli_strings_free(cli_strings *s)
{
    free(s->v);
    s->v = NULL;
    s->n = s->cap = 0;
}

void cli_list_free(cli_list *l)
{
    cli_free_list(l->items);
    l->items = NULL;
    l->n = 0;
}

/* ---- the table, groups expanded -------------------------------------------------- */
#define FLAT_MAX 192
#define NAME_MAX_ 64

typedef struct flat_opt {
    const cli_option *o;
    char name[NAME_MAX_];     /* the full long name, without "--" */
    char prefix[NAME_MAX_];   /* the group's prefix (for the aliases) */
    size_t offset;            /* of the destination in args */
    size_t base;              /* of the option's group struct in args */
    const char *section;      /* the heading it is listed under */
    int count;                /* times given */
} flat_opt;

typedef struct flat {
    flat_opt v[FLAT_MAX];
    size_t n;
} flat;

/* the table t at base (groups expanded, names prefixed); `fixed`: the heading of a
 * named CLI_GROUP, which holds over the SECTIONs of the group's table */
static void flatten_rec(flat *f, const cli_option *t, size_t base, const char *prefix,
                        unsigned mask, const char **section, const char *fixed)
{
    char pfx[NAME_MAX_];
    unsigned idx = 0;   /* the entry's number among the options (sections not counted) */
    for (size_t i = 0; t[i].kind != CLI_KIND_END; i++) {
        const cli_option *o = &t[i];
        if (o->kind != CLI_KIND_SECTION && mask != 0 && (idx >= 32 || !(mask & (1u << idx++))))
            continue;
        if (o->kind != CLI_KIND_SECTION && mask == 0)
            idx++;
        if (o->kind == CLI_KIND_SECTION) {
            *section = o->name;
            continue;
        }
        if (o->kind == CLI_KIND_GROUP) {
            const char *saved = *section;
            snprintf(pfx, sizeof pfx, "%s%s", prefix, o->prefix ? o->prefix : "");
            flatten_rec(f, o->group, base + o->offset, pfx, o->mask, section,
                        o->name != NULL ? o->name : fixed);
            *section = saved;
            continue;
        }
        if (f->n == FLAT_MAX)
            return;
        flat_opt *e = &f->v[f->n++];
        e->o = o;
        snprintf(e->name, sizeof e->name, "%s%s", prefix, o->name);
        snprintf(e->prefix, sizeof e->prefix, "%s", prefix);
        e->offset = base + o->offset;
        e->base = base;
        e->section = fixed != NULL ? fixed : *section;
        e->count = 0;
    }
}

static void flatten(const gb_command *cmd, flat *f)
{
    f->n = 0;
    const char *section = "options";
    if (cmd->options != NULL)
        flatten_rec(f, cmd->options, 0, "", 0, &section, NULL);
}

/* alias k of e ("old|older"), with the group's prefix, into buf; 0 when there is none */
static int alias_name(const flat_opt *e, size_t k, char *buf, size_t size)
{
    const char *a = e->o->aliases;
    if (a == NULL)
        return 0;
    for (size_t i = 0; i < k; i++) {
        a = strchr(a, '|');
        if (a == NULL)
            return 0;
        a++;
    }
    size_t len = strcspn(a, "|");
    if (len == 0)
        return 0;
    snprintf(buf, size, "%s%.*s", e->prefix, (int)len, a);
    return 1;
}

static int takes_value(const cli_option *o)
{
    if (o->kind == CLI_KIND_FLAG)
        return 0;
    if (o->kind == CLI_KIND_CALLBACK)
        return o->metavar != NULL;
    return 1;
}

int cli_each_option(const gb_command *cmd,
                    int (*fn)(const cli_option *o, const char *name, const char *canonical, void *user),
                    void *user)
{
    flat *f = malloc(sizeof *f);
    if (f == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    flatten(cmd, f);
    int rc = 0;
    char al[NAME_MAX_];
    for (size_t i = 0; i < f->n && rc == 0; i++) {
        rc = fn(f->v[i].o, f->v[i].name, NULL, user);
        for (size_t k = 0; rc == 0 && alias_name(&f->v[i], k, al, sizeof al); k++)
            rc = fn(f->v[i].o, al, f->v[i].name, user);
    }
    free(f);
    return rc;
}

const cli_option cli_output_table[] = {
    CLI_SECTION("output"),
    CLI_FLAG("json", 0, cli_output, json, "print one JSON document on stdout (its keys: below)"),
    CLI_PATH("output", 'o', cli_output, path, "FILE",
             "write the result to FILE, in the format its extension names (below)"),
    CLI_PATH("output", 'o', cli_output, path, "DIR", "write the results into the folder DIR (below)"),
    CLI_END_OPTIONS
};

/* ---- value checks ------------------------------------------------------------------ */
/* "an even integer in [4, 16777216]", "a number in (0, 0.5)", "an integer >= 1" */
static void describe(const cli_option *o, char *buf, size_t size)
{
    int integer = o->kind == CLI_KIND_INT || o->kind == CLI_KIND_SIZE;
    const char *what = integer ? (o->flags & CLI_EVEN ? "an even integer" : "an integer") : "a number";
    int has_lo = isfinite(o->lo) && o->lo > -1e300, has_hi = isfinite(o->hi) && o->hi < 1e300;
    if (o->lo == 0.0 && o->hi == 0.0)
        has_lo = has_hi = 0;
    if (has_lo && has_hi)
        snprintf(buf, size, "%s in %c%.10g, %.10g%c", what, (o->flags & CLI_LO_OPEN) ? '(' : '[', o->lo,
                 o->hi, (o->flags & CLI_HI_OPEN) ? ')' : ']');
    else if (has_lo)
        snprintf(buf, size, "%s %s %.10g", what, (o->flags & CLI_LO_OPEN) ? ">" : ">=", o->lo);
    else if (has_hi)
        snprintf(buf, size, "%s %s %.10g", what, (o->flags & CLI_HI_OPEN) ? "<" : "<=", o->hi);
    else
        snprintf(buf, size, "%s", what);
}

/* the accepted values for --help: "in [0, 0.5)", ">= 4, even"; "" when any */
static void range_text(const cli_option *o, char *buf, size_t size)
{
    buf[0] = '\0';
    if (o->kind != CLI_KIND_INT && o->kind != CLI_KIND_SIZE && o->kind != CLI_KIND_DOUBLE)
        return;
    char what[128];
    describe(o, what, sizeof what);
    const char *r = strstr(what, " in ");
    const char *ge = strstr(what, " >");
    const char *le = strstr(what, " <");
    const char *bound = r ? r + 1 : ge ? ge + 1 : le ? le + 1 : NULL;
    if (bound == NULL)
        return;
    snprintf(buf, size, "%s%s", bound, (o->flags & CLI_EVEN) ? ", even" : "");
}

static int in_range(const cli_option *o, double v)
{
    if (o->lo == 0.0 && o->hi == 0.0)
        return 1;
    if (o->flags & CLI_LO_OPEN ? !(v > o->lo) : !(v >= o->lo))
        return 0;
    if (o->flags & CLI_HI_OPEN ? !(v < o->hi) : !(v <= o->hi))
        return 0;
    return 1;
}

static int bad_value(const cli_option *o, const char *name, const char *arg)
{
    char what[128];
    describe(o, what, sizeof what);
    return gb_error_set(GB_EINVAL, "%s: '%s' is not %s", name, arg, what);
}

static int strings_push(cli_strings *s, const char *v)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 8;
        const char **nv = realloc(s->v, cap * sizeof *nv);
        if (nv == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        s->v = nv;
        s->cap = cap;
    }
    s->v[s->n++] = v;
    return GB_OK;
}

static int store(const flat_opt *e, void *args, const char *name, const char *arg)
{
    const cli_option *o = e->o;
    void *dest = (char *)args + e->offset;
    char *end;
    int rc = GB_OK;
    switch (o->kind) {
    case CLI_KIND_FLAG:
        *(int *)dest = o->value;
        break;
    case CLI_KIND_INT:
    case CLI_KIND_SIZE: {
        errno = 0;
        long v = strtol(arg, &end, 10);
        if (arg[0] == '\0' || *end != '\0' || errno != 0 || !in_range(o, (double)v) ||
            (o->kind == CLI_KIND_SIZE && v < 0))
            return bad_value(o, name, arg);
        if ((o->flags & CLI_EVEN) && v % 2 != 0) {
            char what[128];
            describe(o, what, sizeof what);
            return gb_error_set(GB_EINVAL, "%s: '%s' is odd (not %s)", name, arg, what);
        }
        if (o->kind == CLI_KIND_INT)
            *(long *)dest = v;
        else
            *(size_t *)dest = (size_t)v;
        break;
    }
    case CLI_KIND_DOUBLE: {
        errno = 0;
        double v = strtod(arg, &end);
        if (arg[0] == '\0' || *end != '\0' || errno == ERANGE || !isfinite(v) || !in_range(o, v))
            return bad_value(o, name, arg);
        *(double *)dest = v;
        break;
    }
    case CLI_KIND_PATH:
        if (arg[0] == '\0')
            return gb_error_set(GB_EINVAL, "%s: an empty file name", name);
        /* fall through */
    case CLI_KIND_STRING:
        *(const char **)dest = arg;
        break;
    case CLI_KIND_CHOICE: {
        for (int k = 0; o->choices[k] != NULL; k++)
            if (strcmp(o->choices[k], arg) == 0) {
                *(int *)dest = k;
                goto stored;
            }
        char list[256] = "";
        size_t len = 0, n = 0;
        while (o->choices[n] != NULL)
            n++;
        for (size_t k = 0; k < n && len < sizeof list; k++)
            len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", o->choices[k],
                                    k + 2 < n ? ", " : k + 1 < n ? " or " : "");
        return gb_error_set(GB_EINVAL, "%s: '%s' is not %s", name, arg, list);
    }
    case CLI_KIND_KEYVAL: {
        const char *eq = strchr(arg, '=');
        if (eq == NULL || eq == arg)
            return gb_error_set(GB_EINVAL, "%s: '%s' is not %s", name, arg, o->metavar);
        rc = strings_push(dest, arg);
        break;
    }
    case CLI_KIND_STRINGS:
        rc = strings_push(dest, arg);
        break;
    case CLI_KIND_LIST: {
        cli_list *l = dest;
        cli_list_free(l);
        rc = cli_split_list(name, arg, &l->items, &l->n);
        break;
    }
    case CLI_KIND_CALLBACK:
        return o->fn((char *)args + e->base, o, name, arg);
    default:
        return gb_error_set(GB_EINVAL, "%s: an option of unknown kind", name);
    }
stored:
    if (rc == GB_OK && o->fn != NULL)
        rc = o->fn((char *)args + e->base, o, name, arg);
    return rc;
}

/* ---- the parse ------------------------------------------------------------------------ */
static int looks_numeric(const char *s)
{
    char *end;
    errno = 0;
    (void)strtod(s, &end);
    return s[0] != '\0' && *end == '\0';
}

static int find_long(const flat *f, const char *name, size_t len)
{
    char al[NAME_MAX_];
    for (size_t i = 0; i < f->n; i++) {
        if (strlen(f->v[i].name) == len && strncmp(f->v[i].name, name, len) == 0)
            return (int)i;
        for (size_t k = 0; alias_name(&f->v[i], k, al, sizeof al); k++)
            if (strlen(al) == len && strncmp(al, name, len) == 0)
                return (int)i;
    }
    return -1;
}

static int unknown_long(const char *cmd, const flat *f, const char *word)
{
    const char *cands[FLAT_MAX * 3 + 1];
    const char *canon[FLAT_MAX * 3 + 1];
    char (*al)[NAME_MAX_] = malloc(FLAT_MAX * 2 * sizeof *al);
    size_t n = 0, na = 0;
    for (size_t i = 0; i < f->n; i++) {
        cands[n] = f->v[i].name;
        canon[n++] = f->v[i].name;
        for (size_t k = 0; al != NULL && na < FLAT_MAX * 2 && alias_name(&f->v[i], k, al[na], NAME_MAX_); k++) {
            cands[n] = al[na++];
            canon[n++] = f->v[i].name;
        }
    }
    cands[n] = "help";
    canon[n++] = "help";
    const char *s = cli_suggest(word, cands, n);
    for (size_t i = 0; s != NULL && i < n; i++)
        if (cands[i] == s) {
            s = canon[i];
            break;
        }
    int rc = s ? cli_usage(cmd, "unknown option '--%s': did you mean --%s?", word, s)
               : cli_usage(cmd, "unknown option '--%s'", word);
    free(al);
    return rc;
}

static int report(const char *cmd, int code)
{
    if (code == GB_EINVAL)
        return cli_usage(cmd, "%s", gb_error_message());
    return cli_fail(cmd, code, NULL);
}

int cli_parse(const gb_command *cmd, int argc, char **argv, void *args)
{
    const char *c = cmd->name;
    flat *f = malloc(sizeof *f);
    const char **pos = malloc(((size_t)argc + 1) * sizeof *pos);
    if (f == NULL || pos == NULL) {
        free(f);
        free(pos);
        return cli_fail(c, GB_ENOMEM, "out of memory");
    }
    flatten(cmd, f);
    size_t npos = 0;
    int only_pos = 0, rc = 0;
    char label[NAME_MAX_ + 4];
    for (int i = 1; i < argc && rc == 0; i++) {
        const char *a = argv[i];
        if (only_pos || a[0] != '-' || a[1] == '\0' ||
            ((cmd->flags & CLI_CMD_NUMBERS) && looks_numeric(a))) {
            pos[npos++] = a;
            continue;
        }
        if (strcmp(a, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            cli_print_help(cmd, stdout);
            rc = cli_finish_stdout(c);
            rc = rc == 0 ? -1 : rc;
            break;
        }
        int k;
        const char *val = NULL;
        if (a[1] == '-') {
            const char *name = a + 2, *eq = strchr(name, '=');
            size_t len = eq ? (size_t)(eq - name) : strlen(name);
            k = find_long(f, name, len);
            if (k < 0) {
                char word[NAME_MAX_];
                snprintf(word, sizeof word, "%.*s", (int)(len < NAME_MAX_ - 1 ? len : NAME_MAX_ - 1), name);
                rc = unknown_long(c, f, word);
                break;
            }
            if (eq != NULL)
                val = eq + 1;
            snprintf(label, sizeof label, "--%s", f->v[k].name);
        } else {
            k = -1;
            for (size_t j = 0; j < f->n; j++)
                if (f->v[j].o->short_name == a[1])
                    k = (int)j;
            if (k < 0) {
                rc = cli_usage(c, "unknown option '-%c'", a[1]);
                break;
            }
            if (a[2] != '\0') {
                if (!takes_value(f->v[k].o)) {
                    rc = cli_usage(c, "unknown option '%s'", a);
                    break;
                }
                val = a + 2;
            }
            snprintf(label, sizeof label, "-%c", a[1]);
        }
        flat_opt *e = &f->v[k];
        if (takes_value(e->o)) {
            if (val == NULL) {
                if (i + 1 >= argc) {
                    rc = cli_usage(c, "option '%s' needs a value", a);
                    break;
                }
                val = argv[++i];
            }
        } else if (val != NULL) {
            rc = cli_usage(c, "option '%s' takes no value", label);
            break;
        }
        /* a flag given twice means the same; a value given twice is a mistake */
        if (e->count > 0 && takes_value(e->o) && !(e->o->flags & CLI_REPEAT)) {
            rc = cli_usage(c, "option '--%s' given twice (it takes one value)", e->name);
            break;
        }
        e->count++;
        /* messages name the option as the table spells it */
        char full[NAME_MAX_ + 4];
        snprintf(full, sizeof full, "--%s", e->name);
        int code = store(e, args, full, val);
        if (code != GB_OK)
            rc = report(c, code);
    }
    if (rc == 0) {
        size_t p = 0;
        const cli_positional *ps = cmd->positionals;
        for (size_t j = 0; ps != NULL && ps[j].metavar != NULL && rc == 0; j++) {
            void *dest = (char *)args + ps[j].offset;
            if (ps[j].flags & CLI_MANY) {
                for (; p < npos && rc == 0; p++)
                    if (strings_push(dest, pos[p]) != GB_OK)
                        rc = cli_fail(c, GB_ENOMEM, "out of memory");
                if (rc == 0 && ((cli_strings *)dest)->n == 0 && !(ps[j].flags & CLI_OPTIONAL))
                    rc = ps[j].missing ? cli_usage(c, "%s", ps[j].missing)
                                       : cli_usage(c, "no %s given", ps[j].metavar);
            } else if (p < npos) {
                *(const char **)dest = pos[p++];
            } else if (!(ps[j].flags & CLI_OPTIONAL)) {
                rc = ps[j].missing ? cli_usage(c, "%s", ps[j].missing)
                                   : cli_usage(c, "no %s given", ps[j].metavar);
            }
        }
        if (rc == 0 && p < npos) {
            if (p > 0)
                rc = cli_usage(c, "one %s only ('%s' is extra)", ps[p - 1].metavar, pos[p]);
            else
                rc = cli_usage(c, "unexpected argument '%s'", pos[p]);
        }
    }
    free(pos);
    free(f);
    return rc;
}

/* ---- --help ---------------------------------------------------------------------------- */
#define HELP_COL 25
#define HELP_WIDTH 79

/* text wrapped to HELP_WIDTH, continuation lines at `indent`; `col` is where the cursor
 * is; an explicit '\n' breaks the line */
static void wrap(FILE *out, const char *text, int indent, int col)
{
    const char *p = text;
    int at_start = 1;
    while (*p) {
        if (*p == '\n') {
            fprintf(out, "\n%*s", indent, "");
            col = indent;
            at_start = 1;
            p++;
            continue;
        }
        if (*p == ' ') {
            p++;
            continue;
        }
        size_t len = strcspn(p, " \n");
        if (!at_start && col + 1 + (int)len > HELP_WIDTH) {
            fprintf(out, "\n%*s", indent, "");
            col = indent;
            at_start = 1;
        }
        if (!at_start) {
            fputc(' ', out);
            col++;
        }
        fwrite(p, 1, len, out);
        col += (int)len;
        at_start = 0;
        p += len;
    }
    fputc('\n', out);
}

/* prose: a paragraph (blank-line separated) with an indented line is printed as it
 * is (examples, tables); the others are filled to HELP_WIDTH */
static void print_prose(FILE *out, const char *text)
{
    const char *p = text;
    while (*p) {
        if (*p == '\n') {
            fputc('\n', out);
            p++;
            continue;
        }
        const char *end = strstr(p, "\n\n");
        size_t len = end ? (size_t)(end - p) + 1 : strlen(p);
        int verbatim = 0;
        for (size_t i = 0; i < len; i++)
            if ((i == 0 || p[i - 1] == '\n') && p[i] == ' ')
                verbatim = 1;
        if (verbatim) {
            fwrite(p, 1, len, out);
            if (p[len - 1] != '\n')
                fputc('\n', out);
        } else {
            char *flat = strndup(p, len);
            if (flat == NULL)
                return;
            for (char *q = flat; *q; q++)
                if (*q == '\n')
                    *q = ' ';
            wrap(out, flat, 0, 0);
            free(flat);
        }
        p += len;
    }
}

static void help_line(FILE *out, const char *left, const char *help)
{
    int n = fprintf(out, "  %s", left);
    if (help == NULL || help[0] == '\0') {
        fputc('\n', out);
        return;
    }
    if (n >= HELP_COL - 1) {
        fprintf(out, "\n%*s", HELP_COL, "");
        n = HELP_COL;
    } else {
        fprintf(out, "%*s", HELP_COL - n, "");
        n = HELP_COL;
    }
    wrap(out, help, HELP_COL, n);
}

static void option_left(const flat_opt *e, char *buf, size_t size)
{
    const cli_option *o = e->o;
    int n = 0;
    if (o->short_name)
        n = snprintf(buf, size, "-%c, ", o->short_name);
    n += snprintf(buf + n, size - (size_t)n, "--%s", e->name);
    if (takes_value(o) && o->metavar != NULL)
        snprintf(buf + n, size - (size_t)n, " %s", o->metavar);
}

static void print_usage_lines(const gb_command *cmd, FILE *out)
{
    if (cmd->synopsis != NULL) {
        const char *s = cmd->synopsis;
        int first = 1;
        while (*s) {
            size_t len = strcspn(s, "\n");
            fprintf(out, "%s gearbench %s %.*s\n", first ? "usage:" : "      ", cmd->name, (int)len, s);
            first = 0;
            s += len;
            if (*s == '\n')
                s++;
        }
        return;
    }
    fprintf(out, "usage: gearbench %s", cmd->name);
    for (size_t j = 0; cmd->positionals != NULL && cmd->positionals[j].metavar != NULL; j++) {
        const cli_positional *p = &cmd->positionals[j];
        fprintf(out, " %s%s%s%s", p->flags & CLI_OPTIONAL ? "[" : "", p->metavar,
                p->flags & CLI_MANY ? "..." : "", p->flags & CLI_OPTIONAL ? "]" : "");
    }
    fprintf(out, " [options]\n");
}

void cli_print_help(const gb_command *cmd, FILE *out)
{
    flat *f = malloc(sizeof *f);
    if (f == NULL)
        return;
    flatten(cmd, f);
    print_usage_lines(cmd, out);
    if (cmd->description != NULL) {
        fputc('\n', out);
        print_prose(out, cmd->description);
    }
    int has_pos_help = 0;
    for (size_t j = 0; cmd->positionals != NULL && cmd->positionals[j].metavar != NULL; j++)
        has_pos_help |= cmd->positionals[j].help != NULL;
    if (has_pos_help) {
        fprintf(out, "\narguments:\n");
        for (size_t j = 0; cmd->positionals[j].metavar != NULL; j++)
            help_line(out, cmd->positionals[j].metavar, cmd->positionals[j].help);
    }
    const char *section = NULL;
    char left[160], al[NAME_MAX_];
    for (size_t i = 0; i < f->n; i++) {
        const flat_opt *e = &f->v[i];
        if (section == NULL || strcmp(section, e->section) != 0) {
            section = e->section;
            fprintf(out, "\n%s:\n", section);
        }
        option_left(e, left, sizeof left);
        char range[128], help[1024];
        range_text(e->o, range, sizeof range);
        if (range[0] != '\0' && e->o->help != NULL)
            snprintf(help, sizeof help, "%s; values %s", e->o->help, range);
        else
            snprintf(help, sizeof help, "%s", e->o->help ? e->o->help : range);
        help_line(out, left, help);
        for (size_t k = 0; alias_name(e, k, al, sizeof al); k++) {
            char l2[NAME_MAX_ + 4], h2[NAME_MAX_ + 40];
            snprintf(l2, sizeof l2, "--%s", al);
            snprintf(h2, sizeof h2, "deprecated: the old name of --%s", e->name);
            help_line(out, l2, h2);
        }
    }
    if (section == NULL)
        fprintf(out, "\noptions:\n");
    help_line(out, "-h, --help", "this text");
    if (cmd->epilog != NULL) {
        fputc('\n', out);
        print_prose(out, cmd->epilog);
    }
    free(f);
}

/* ---- the man page ------------------------------------------------------------------------ */
/* text escaped for roff: backslashes, a leading '.' or '\'', and (names) dashes */
static void roff(FILE *out, const char *s, size_t len, int dashes)
{
    for (size_t i = 0; i < len && s[i]; i++) {
        char ch = s[i];
        if ((i == 0 || s[i - 1] == '\n') && (ch == '.' || ch == '\''))
            fputs("\\&", out);
        if (ch == '\\')
            fputs("\\e", out);
        else if (ch == '-' && dashes)
            fputs("\\-", out);
        else
            fputc(ch, out);
    }
}

static void roff_str(FILE *out, const char *s, int dashes)
{
    roff(out, s, strlen(s), dashes);
}

/* prose: paragraphs split on blank lines; a paragraph with an indented line is
 * printed as it is (no fill), others filled */
static void roff_prose(FILE *out, const char *text)
{
    const char *p = text;
    while (*p) {
        while (*p == '\n')
            p++;
        if (*p == '\0')
            break;
        const char *end = strstr(p, "\n\n");
        size_t len = end ? (size_t)(end - p) : strlen(p);
        int verbatim = 0;
        for (size_t i = 0; i < len; i++)
            if ((i == 0 || p[i - 1] == '\n') && p[i] == ' ')
                verbatim = 1;
        fputs(".PP\n", out);
        if (verbatim)
            fputs(".nf\n", out);
        const char *q = p;
        while (q < p + len) {
            size_t l = strcspn(q, "\n");
            if (q + l > p + len)
                l = (size_t)(p + len - q);
            /* roff collapses no leading spaces in no-fill mode; keep them as they are */
            roff(out, q, l, 0);
            fputc('\n', out);
            q += l;
            if (*q == '\n')
                q++;
        }
        if (verbatim)
            fputs(".fi\n", out);
        p += len;
    }
}

void cli_print_man(FILE *out, const gb_command *const *cmds, size_t n)
{
    fprintf(out, ".\\\" generated by `gearbench --man` from the option tables (cli/options.c)\n"
                 ".TH GEARBENCH 1 \"\" \"gearbench %s\" \"User Commands\"\n"
                 ".SH NAME\n"
                 "gearbench \\- gear test-bench processing and worm gear LP model validation\n"
                 ".SH SYNOPSIS\n"
                 ".B gearbench\n.I SUBCOMMAND\n.RI [ options ]\n.br\n"
                 ".B gearbench help\n.I SUBCOMMAND\n.br\n"
                 ".B gearbench\n.BR \\-\\-help \" | \" \\-\\-version \" | \" \\-\\-man\n"
                 ".SH DESCRIPTION\n"
                 "One subcommand per processing step. Options are exact (no abbreviations); an\n"
                 "unknown one is refused with the nearest known name; an old spelling kept as a\n"
                 "deprecated alias is listed with its command.\n"
                 ".SH COMMANDS\n", GB_VERSION);
    for (size_t c = 0; c < n; c++) {
        const gb_command *cmd = cmds[c];
        fprintf(out, ".SS \"gearbench %s\"\n", cmd->name);
        roff_str(out, cmd->summary, 0);
        fputs(".\n.PP\n.nf\n", out);
        char *buf = NULL;
        size_t size = 0;
        FILE *m = open_memstream(&buf, &size);
        if (m != NULL) {
            print_usage_lines(cmd, m);
            fclose(m);
            roff_str(out, buf, 1);
            free(buf);
        }
        fputs(".fi\n", out);
        if (cmd->description != NULL)
            roff_prose(out, cmd->description);
        for (size_t j = 0; cmd->positionals != NULL && cmd->positionals[j].metavar != NULL; j++) {
            if (cmd->positionals[j].help == NULL)
                continue;
            fprintf(out, ".TP\n.I ");
            roff_str(out, cmd->positionals[j].metavar, 0);
            fputc('\n', out);
            roff_str(out, cmd->positionals[j].help, 0);
            fputc('\n', out);
        }
        flat *f = malloc(sizeof *f);
        if (f == NULL)
            continue;
        flatten(cmd, f);
        const char *section = NULL;
        char al[NAME_MAX_];
        for (size_t i = 0; i < f->n; i++) {
            const flat_opt *e = &f->v[i];
            if (section == NULL || strcmp(section, e->section) != 0) {
                section = e->section;
                fputs(".PP\n.B ", out);
                roff_str(out, section, 0);
                fputc('\n', out);
            }
            fputs(".TP\n", out);
            int value = takes_value(e->o) && e->o->metavar != NULL;
            fputs(value ? ".BI " : ".B ", out);
            if (e->o->short_name)
                fprintf(out, "\"\\-%c, \\-\\-", e->o->short_name);
            else
                fputs("\\-\\-", out);
            roff_str(out, e->name, 1);
            if (e->o->short_name)
                fputc('"', out);
            if (value) {
                fputs(" \" ", out);
                roff_str(out, e->o->metavar, 0);
                fputc('"', out);
            }
            fputc('\n', out);
            char range[128], help[1024];
            range_text(e->o, range, sizeof range);
            if (range[0] != '\0' && e->o->help != NULL)
                snprintf(help, sizeof help, "%s; values %s", e->o->help, range);
            else
                snprintf(help, sizeof help, "%s", e->o->help ? e->o->help : range);
            if (help[0] != '\0') {
                /* one filled paragraph: explicit breaks become roff breaks */
                const char *h = help;
                while (*h) {
                    size_t l = strcspn(h, "\n");
                    roff(out, h, l, 0);
                    fputc('\n', out);
                    h += l;
                    if (*h == '\n') {
                        fputs(".br\n", out);
                        h++;
                    }
                }
            }
            for (size_t k = 0; alias_name(e, k, al, sizeof al); k++) {
                fputs(".TP\n.B \\-\\-", out);
                roff_str(out, al, 1);
                fputs("\ndeprecated: the old name of\n.BR \\-\\-", out);
                roff_str(out, e->name, 1);
                fputs(" .\n", out);
            }
        }
        free(f);
        if (cmd->epilog != NULL)
            roff_prose(out, cmd->epilog);
    }
    fputs(".SH \"EXIT STATUS\"\n"
          "0 ok, 1 validation failed its tolerances, 64 usage, 65 bad data, 66 cannot open\n"
          "input, 73 cannot create output, 74 I/O error, 75 output folder busy, 78 bad\n"
          "configuration, 130 cancelled.\n"
          ".SH \"SEE ALSO\"\n"
          "The documentation in the source tree: README.md, docs/cli.md, docs/tach.md,\n"
          "docs/model.md.\n", out);
}
