/* CSV recordings (docs/io.md): a header row `time_s,name1,name2,...`, uniform
 * sampling. Comment lines before the header carry what a plain table cannot:
 *   # sample_rate_hz = 25600        (else estimated from the time column)
 *   # unit NAME = m/s^2             # ppr NAME = 25
 *   # meta KEY = 1200               # meta KEY = "a string"
 * Other '#' lines are comments. Read in ranges (docs/io.md, "Memory"): the open reads the
 * file once, checking every row (its fields, its numbers, the time grid when the rate is
 * declared; else a second pass over the time column checks the grid against the rate
 * the first and last times give) and keeping the byte offset of every block's first row
 * and, up to 128 MB, the blocks' values; a read of a block not kept parses it again, the
 * selected columns into a cache of two blocks, so that channels read side by side parse
 * the file once more. The values are the whole file's, to the bit (the same strtod of
 * the same text). */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "recording_internal.h"
#include "driver.h"
#include "checksum.h"
#include "spool.h"
#include "common/name_index.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <unistd.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A time value may be off its uniform grid by this fraction of the sample interval:
 * enough for times printed with ~6 significant digits of the interval, far too
 * little to hide a missing or repeated sample (a whole interval). */
#define GRID_TOLERANCE 0.05

typedef struct column {
    char *name;
    int selected;
    size_t slot;         /* selected channel columns: the index among them (cache, ch[]) */
} column;

typedef struct directive {
    enum { DIR_UNIT, DIR_PPR, DIR_META } kind;
    char *key;
    char *value;
    int quoted;
    size_t line;
} directive;

/* Where block b's first row starts: its byte offset and line number; its values when the
 * first pass kept them (vals[slot * block_rows + k]), else NULL. */
typedef struct block_mark {
    off_t offset;
    size_t line;
    double *kept;
} block_mark;

/* A block of rows parsed: vals[slot * block_rows + k] for its row k. */
typedef struct block_cache {
    size_t block;        /* SIZE_MAX: empty */
    double *vals;
    unsigned long used;  /* last use, for the older of the two */
} block_cache;

typedef struct csv_reader {
    gb_io_reader base;   /* first: the driver interface */
    const char *path;
    const gb_read_options *opt;
    column *cols;        /* cols[0] is time_s */
    size_t ncols, nsel;  /* columns; selected channel columns */
    directive *dirs;
    size_t ndirs, capdirs;
    double rate;         /* from `# sample_rate_hz`, 0 if absent */
    size_t rate_line;
    size_t rows;
    size_t first_row_line;   /* line of data row 1 */
    int rows_contiguous;     /* no blank or comment line among the rows: row i is on line first + i */
    double t0, t_last;       /* time of the first and last row */
    gb_name_index index;     /* column name -> column */
    size_t block_rows;       /* rows per block */
    block_mark *marks;       /* [ceil(rows / block_rows)] */
    size_t nmarks, capmarks;
    FILE *fp;                /* open for the reads */
    char *line;              /* getline's buffer */
    size_t line_cap;
    block_cache cache[2];
    unsigned long clock;
    size_t kept_doubles;     /* values kept by the first pass */
    double *scratch;         /* the first pass's block beyond the budget */
    char *path_copy;
    /* the checksum (docs/io.md "Checksums and corruption"), computed by the first pass */
    int crc_on;              /* next_line sums what it reads */
    uint32_t crc, crc_before;   /* of every byte read; of those before the last line */
    int sum_expected;        /* the file's directive says a trailer ends it */
    int sum_found;
    uint32_t sum;            /* the trailer's value */
    size_t sum_line;
} csv_reader;

/* The cache's budget per block (doubles), whatever the column count: blocks of 64 Ki rows
 * for up to 64 channels, fewer rows for wider files, at least 16. */
#define BLOCK_DOUBLES ((size_t)4 << 20)
#define BLOCK_ROWS_MAX ((size_t)65536)
/* The first pass keeps the blocks it parsed up to this many values (128 MB): a file of
 * up to 16 Mi values is parsed once, as a whole read would; beyond, the later blocks are
 * parsed again when read (twice the parsing, memory bounded). */
#define KEPT_DOUBLES_MAX ((size_t)16 << 20)

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    return s;
}

/* Strictly a number, the whole (trimmed) string: "nan" and "inf" included; values
 * beyond the double range become +-inf (a recording may hold them). */
static int parse_number(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s)
        return 0;
    while (isspace((unsigned char)*end))
        end++;
    if (*end != '\0')
        return 0;
    *out = v;
    return 1;
}

/* A double-quoted string with \" \\ \n \r \t escapes, in place. */
static int unquote(char *s, size_t *len_out)
{
    char *w = s;
    const char *r = s + 1;
    for (;;) {
        if (*r == '\0')
            return 0;
        if (*r == '"')
            break;
        if (*r == '\\') {
            r++;
            switch (*r) {
            case 'n': *w++ = '\n'; break;
            case 'r': *w++ = '\r'; break;
            case 't': *w++ = '\t'; break;
            case '"': case '\\': *w++ = *r; break;
            default: return 0;
            }
            r++;
        } else {
            *w++ = *r++;
        }
    }
    r++;
    while (isspace((unsigned char)*r))
        r++;
    if (*r != '\0')
        return 0;
    *w = '\0';
    *len_out = (size_t)(w - s);
    return 1;
}

static int add_directive(csv_reader *r, int kind, const char *key, const char *value, int quoted,
                         size_t line)
{
    if (r->ndirs == r->capdirs) {
        size_t cap = r->capdirs ? r->capdirs * 2 : 16;
        directive *p = cap > SIZE_MAX / sizeof *p ? NULL : realloc(r->dirs, cap * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        r->dirs = p;
        r->capdirs = cap;
    }
    directive *d = &r->dirs[r->ndirs];
    d->kind = kind;
    d->key = strdup(key);
    d->value = strdup(value);
    d->quoted = quoted;
    d->line = line;
    if (d->key == NULL || d->value == NULL) {
        free(d->key);
        free(d->value);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    r->ndirs++;
    return GB_OK;
}

/* A comment line before the header; `text` follows the '#'. Lines without '=' or
 * without a known keyword are plain comments. */
static int parse_comment(csv_reader *r, char *text, size_t line)
{
    char *eq = strchr(text, '=');
    if (eq == NULL)
        return GB_OK;
    *eq = '\0';
    char *lhs = trim(text), *value = trim(eq + 1);
    int quoted = 0;
    if (value[0] == '"') {
        size_t len;
        if (!unquote(value, &len))
            return gb_error_set(GB_EDATA, "'%s' line %zu: unterminated or badly escaped string",
                                r->path, line);
        if (strlen(value) != len)
            return gb_error_set(GB_EDATA, "'%s' line %zu: a NUL byte in a string", r->path, line);
        quoted = 1;
    }
    if (strcmp(lhs, "sample_rate_hz") == 0) {
        if (quoted || !parse_number(value, &r->rate) || !isfinite(r->rate) || r->rate <= 0.0)
            return gb_error_set(GB_EDATA, "'%s' line %zu: sample_rate_hz '%s' is not a finite number > 0",
                                r->path, line, value);
        r->rate_line = line;
        return GB_OK;
    }
    static const struct { const char *word; int kind; } kw[] = {
        { "unit", DIR_UNIT }, { "ppr", DIR_PPR }, { "meta", DIR_META } };
    for (size_t k = 0; k < sizeof kw / sizeof kw[0]; k++) {
        size_t wl = strlen(kw[k].word);
        if (strncmp(lhs, kw[k].word, wl) == 0 && isspace((unsigned char)lhs[wl])) {
            char *key = trim(lhs + wl);
            if (key[0] == '\0')
                return gb_error_set(GB_EDATA, "'%s' line %zu: '%s' without a name", r->path, line,
                                    kw[k].word);
            return add_directive(r, kw[k].kind, key, value, quoted, line);
        }
    }
    return GB_OK;
}

/* Split the header (in place) into columns; the first must be time_s. */
static int parse_header(csv_reader *r, char *line, size_t lineno)
{
    size_t n = 1;
    for (const char *p = line; *p; p++)
        n += *p == ',';
    r->cols = calloc(n, sizeof *r->cols);
    if (r->cols == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    char *p = line;
    for (size_t i = 0; i < n; i++) {
        char *comma = strchr(p, ',');
        if (comma != NULL)
            *comma = '\0';
        char *name = trim(p);
        size_t len = strlen(name);
        if (len >= 2 && name[0] == '"' && name[len - 1] == '"') {
            name[len - 1] = '\0';
            name++;
        }
        if (name[0] == '\0')
            return gb_error_set(GB_EDATA, "'%s' line %zu: column %zu has no name", r->path, lineno, i + 1);
        if ((r->cols[i].name = strdup(name)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        r->ncols = i + 1;
        int dup = gb_name_index_put(&r->index, r->cols[i].name, i, NULL);
        if (dup == 1)
            return gb_error_set(GB_EDATA, "'%s' line %zu: duplicate column '%s'", r->path, lineno, name);
        if (dup != GB_OK)
            return dup;
        p = comma ? comma + 1 : p + strlen(p);
    }
    if (strcmp(r->cols[0].name, "time_s") != 0)
        return gb_error_set(GB_EDATA, "'%s' line %zu: the first column is '%s', not 'time_s'",
                            r->path, lineno, r->cols[0].name);
    if (r->ncols < 2)
        return gb_error_set(GB_EDATA, "'%s' line %zu: no channel columns after time_s", r->path, lineno);
    const char **names = malloc((r->ncols - 1) * sizeof *names);
    if (names == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 1; i < r->ncols; i++)
        names[i - 1] = r->cols[i].name;
    int rc = gb_io_selection_missing(r->opt, r->path, names, r->ncols - 1);
    free(names);
    r->cols[0].selected = 1;
    for (size_t i = 1; i < r->ncols; i++)
        if ((r->cols[i].selected = gb_io_selected(r->opt, r->cols[i].name)) != 0)
            r->cols[i].slot = r->nsel++;
    r->block_rows = r->nsel > 0 ? BLOCK_DOUBLES / r->nsel : BLOCK_ROWS_MAX;
    if (r->block_rows > BLOCK_ROWS_MAX)
        r->block_rows = BLOCK_ROWS_MAX;
    if (r->block_rows < 16)
        r->block_rows = 16;
    return rc;
}

/* One data row (in place): every field checked; the time into *t, the selected channel
 * columns into vals[slot * stride] when vals is not NULL. */
static int parse_fields(csv_reader *r, char *line, size_t lineno, double *t, double *vals,
                        size_t stride)
{
    char *p = line;
    size_t i = 0;
    for (;; i++) {
        char *comma = strchr(p, ',');
        if (comma != NULL)
            *comma = '\0';
        if (i < r->ncols && r->cols[i].selected) {
            const column *c = &r->cols[i];
            char *field = trim(p);
            double v;
            if (field[0] == '\0')
                return gb_error_set(GB_EDATA, "'%s' line %zu: empty value in column '%s'",
                                    r->path, lineno, c->name);
            if (!parse_number(field, &v))
                return gb_error_set(GB_EDATA, "'%s' line %zu: '%.40s' in column '%s' is not a number",
                                    r->path, lineno, field, c->name);
            if (i == 0)
                *t = v;
            else if (vals != NULL)
                vals[c->slot * stride] = v;
        }
        if (comma == NULL)
            break;
        p = comma + 1;
    }
    if (i + 1 != r->ncols)
        return gb_error_set(GB_EDATA, "'%s' line %zu: %zu values, expected %zu (one per column of the header)",
                            r->path, lineno, i + 1, r->ncols);
    if (!isfinite(*t))
        return gb_error_set(GB_EDATA, "'%s' line %zu: time_s is not finite", r->path, lineno);
    return GB_OK;
}

/* Data row `row` (0-based) at time t against the grid t0 + row / rate. */
static int check_time(const csv_reader *r, size_t row, double t)
{
    const double dt = 1.0 / r->rate, expect = r->t0 + (double)row * dt;
    if (fabs(t - expect) <= GRID_TOLERANCE * dt + 1e-12 * fabs(expect))
        return GB_OK;
    char where[64] = "";
    if (r->rows_contiguous)
        snprintf(where, sizeof where, " (line %zu)", r->first_row_line + row);
    return gb_error_set(GB_EDATA, "'%s': time_s is not uniform: data row %zu%s is at %.17g s, "
                        "expected %.17g s (sample interval %.6g s)", r->path, row + 1, where, t,
                        expect, dt);
}

/* The next non-blank line at or after the file position (comments before the header
 * are the caller's): *s the trimmed text (NUL-terminated in r->line), *lineno advanced,
 * *offset where the line starts. 1 for a line, 0 at the end, < 0 an error. */
static int next_line(csv_reader *r, char **s, size_t *lineno, off_t *offset)
{
    for (;;) {
        off_t at = ftello(r->fp);
        ssize_t len = getline(&r->line, &r->line_cap, r->fp);
        if (len < 0) {
            if (ferror(r->fp))
                return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno));
            return 0;
        }
        (*lineno)++;
        if (r->crc_on) {
            r->crc_before = r->crc;
            r->crc = gb_io_crc32(r->crc, r->line, (size_t)len);
        }
        if ((size_t)len != strlen(r->line))
            return gb_error_set(GB_EDATA, "'%s' line %zu: not text (a NUL byte)", r->path, *lineno);
        char *t = r->line;
        if (*lineno == 1 && strncmp(t, "\xEF\xBB\xBF", 3) == 0)
            t += 3;
        while (len > 0 && (r->line[len - 1] == '\n' || r->line[len - 1] == '\r'))
            r->line[--len] = '\0';
        while (isspace((unsigned char)*t))
            t++;
        if (*t == '\0')
            continue;
        *s = t;
        *offset = at;
        return 1;
    }
}

static int add_mark(csv_reader *r, off_t offset, size_t line)
{
    if (r->nmarks == r->capmarks) {
        size_t cap = r->capmarks ? r->capmarks * 2 : 64;
        block_mark *p = cap > SIZE_MAX / sizeof *p ? NULL : realloc(r->marks, cap * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        r->marks = p;
        r->capmarks = cap;
    }
    r->marks[r->nmarks++] = (block_mark){ offset, line, NULL };
    return GB_OK;
}

/* Where the first pass puts the values of block b (just marked): a kept block while the
 * budget lasts, else the scratch block (NULL: out of memory). */
static double *first_pass_block(csv_reader *r, size_t b)
{
    const size_t n = r->block_rows * r->nsel;
    if (n == 0)
        return NULL;
    if (r->kept_doubles + n <= KEPT_DOUBLES_MAX) {
        if ((r->marks[b].kept = malloc(n * sizeof(double))) != NULL) {
            r->kept_doubles += n;
            return r->marks[b].kept;
        }
    }
    if (r->scratch == NULL)
        r->scratch = malloc(n * sizeof *r->scratch);
    return r->scratch;
}

/* The trailer "# gearbench-crc32 = 8 hex digits", nothing else on the line. */
static int parse_sum(csv_reader *r, const char *t, size_t lineno)
{
    const char *h = t + sizeof GB_IO_CSV_SUM_PREFIX - 1;
    uint32_t v = 0;
    size_t k = 0;
    for (; k < 8 && isxdigit((unsigned char)h[k]); k++)
        v = v << 4 | (uint32_t)(isdigit((unsigned char)h[k]) ? h[k] - '0' : (tolower((unsigned char)h[k]) - 'a' + 10));
    if (k != 8 || h[8] != '\0')
        return gb_error_set(GB_EDATA, "'%s' line %zu: a malformed checksum line (expected '"
                            GB_IO_CSV_SUM_PREFIX "' and 8 hex digits): the file is corrupt",
                            r->path, lineno);
    r->sum_found = 1;
    r->sum = v;
    r->sum_line = lineno;
    return GB_OK;
}

/* The first pass: comments, header, and every row checked (the grid too when the rate is
 * declared), the block marks kept. */
static int scan(csv_reader *r)
{
    size_t lineno = 0;
    int have_header = 0, rc = GB_OK, got;
    char *t;
    off_t at;
    double *block = NULL;   /* where this block's values go */
    r->crc_on = 1;
    r->crc = 0;
    while ((got = next_line(r, &t, &lineno, &at)) == 1) {
        if (r->sum_found)
            return gb_error_set(GB_EDATA, "'%s' line %zu: text after the checksum line %zu (a "
                                "gearbench CSV ends with it): the file is corrupt or was edited",
                                r->path, lineno, r->sum_line);
        if (*t == '#') {
            if (strncmp(t, GB_IO_CSV_SUM_PREFIX, sizeof GB_IO_CSV_SUM_PREFIX - 1) == 0) {
                if ((rc = parse_sum(r, t, lineno)) != GB_OK)
                    return rc;
                continue;
            }
            if (!have_header && strcmp(t, GB_IO_CSV_SUM_DIRECTIVE) == 0)
                r->sum_expected = 1;
            if (!have_header && (rc = parse_comment(r, t + 1, lineno)) != GB_OK)
                return rc;
            continue;
        }
        if (!have_header) {
            if ((rc = parse_header(r, t, lineno)) != GB_OK)
                return rc;
            have_header = 1;
            continue;
        }
        double time = 0.0;
        if (r->rows % r->block_rows == 0) {
            if ((rc = add_mark(r, at, lineno)) != GB_OK)
                return rc;
            if ((block = first_pass_block(r, r->nmarks - 1)) == NULL && r->nsel > 0)
                return gb_error_set(GB_ENOMEM, "out of memory");
        }
        if ((rc = parse_fields(r, t, lineno, &time,
                               block != NULL ? block + r->rows % r->block_rows : NULL,
                               r->block_rows)) != GB_OK)
            return rc;
        if (r->rows == 0) {
            r->first_row_line = lineno;
            r->rows_contiguous = 1;
            r->t0 = time;
        } else if (lineno != r->first_row_line + r->rows) {
            r->rows_contiguous = 0;
        }
        if (r->rate > 0.0 && (rc = check_time(r, r->rows, time)) != GB_OK)
            return rc;
        r->t_last = time;
        r->rows++;
    }
    r->crc_on = 0;
    if (got < 0)
        return got;
    if (r->sum_found && r->crc_before != r->sum)
        return gb_error_set(GB_EDATA, "'%s': checksum mismatch: the file is corrupt (the CRC-32 of "
                            "its bytes before line %zu is %08" PRIx32 ", that line says %08" PRIx32
                            ")", r->path, r->sum_line, r->crc_before, r->sum);
    if (r->sum_expected && !r->sum_found)
        return gb_error_set(GB_EDATA, "'%s' is truncated: it says a checksum line ends it, and "
                            "there is none (a copy or a write that did not finish)", r->path);
    if (!have_header)
        return gb_error_set(GB_EDATA, "'%s': no header row (expected 'time_s,name,...')", r->path);
    return GB_OK;
}

/* The rate from the time column when the file declares none, and the grid checked in a
 * second pass over it (the rate needs the last time first). */
static int check_grid(csv_reader *r)
{
    if (r->rate > 0.0)
        return GB_OK;
    const size_t n = r->rows;
    if (n < 2)
        return gb_error_set(GB_EDATA, "'%s': %zu data row%s: the sample rate needs two rows "
                            "or a '# sample_rate_hz = ...' line", r->path, n, n == 1 ? "" : "s");
    double span = r->t_last - r->t0;
    if (!(span > 0.0))
        return gb_error_set(GB_EDATA, "'%s': time_s does not increase (%.17g to %.17g)",
                            r->path, r->t0, r->t_last);
    r->rate = (double)(n - 1) / span;
    if (!isfinite(r->rate))
        return gb_error_set(GB_EDATA, "'%s': time_s steps are too small", r->path);
    if (fseeko(r->fp, r->marks[0].offset, SEEK_SET) != 0)
        return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno));
    size_t lineno = r->marks[0].line - 1, row = 0;
    char *t;
    off_t at;
    int got, rc;
    while (row < n && (got = next_line(r, &t, &lineno, &at)) == 1) {
        if (*t == '#')
            continue;
        /* the first pass checked every field: only the time is read again */
        char *comma = strchr(t, ',');
        if (comma != NULL)
            *comma = '\0';
        double time = 0.0;
        if (!parse_number(trim(t), &time))
            return gb_error_set(GB_EDATA, "'%s' changed while it was read (line %zu)", r->path, lineno);
        if ((rc = check_time(r, row, time)) != GB_OK)
            return rc;
        row++;
    }
    if (row < n)
        return gb_error_set(GB_EDATA, "'%s' changed while it was read (%zu of %zu rows)", r->path,
                            row, n);
    return GB_OK;
}

/* Units and ppr into the channels, checked against the columns (meta is csv_meta's). */
static int apply_directives(csv_reader *r, gb_channel *ch)
{
    for (size_t k = 0; k < r->ndirs; k++) {
        const directive *d = &r->dirs[k];
        if (d->kind == DIR_META)
            continue;
        long c = gb_name_index_get(&r->index, d->key);
        if (c < 1)
            return gb_error_set(GB_EDATA, "'%s' line %zu: %s for '%s', which is not a column",
                                r->path, d->line, d->kind == DIR_UNIT ? "unit" : "ppr", d->key);
        const column *col = &r->cols[c];
        if (!col->selected)
            continue;   /* a column left out by the selection */
        if (d->kind == DIR_UNIT) {
            ch[col->slot].unit = d->value;
        } else {
            double v;
            if (d->quoted || !parse_number(d->value, &v) || !(v >= 0.0 && v <= INT_MAX) || v != floor(v))
                return gb_error_set(GB_EDATA, "'%s' line %zu: ppr '%s' is not an integer >= 0",
                                    r->path, d->line, d->value);
            ch[col->slot].ppr = (int)v;
        }
    }
    return GB_OK;
}

static int csv_meta(gb_io_reader *base, gb_recording *rec)
{
    csv_reader *r = (csv_reader *)base;
    for (size_t k = 0; k < r->ndirs; k++) {
        const directive *d = &r->dirs[k];
        if (d->kind != DIR_META)
            continue;
        double v;
        int rc = !d->quoted && parse_number(d->value, &v) ? gb_recording_set_meta_number(rec, d->key, v)
                                                           : gb_recording_set_meta_string(rec, d->key, d->value);
        if (rc != GB_OK)
            return rc;
    }
    return GB_OK;
}

/* Block b parsed into a cache slot (the older one when neither holds it). */
static int load_block(csv_reader *r, size_t b, const double **vals)
{
    if (r->marks[b].kept != NULL) {
        *vals = r->marks[b].kept;
        return GB_OK;
    }
    block_cache *c = NULL;
    for (int k = 0; k < 2; k++)
        if (r->cache[k].block == b)
            c = &r->cache[k];
    if (c != NULL) {
        c->used = ++r->clock;
        *vals = c->vals;
        return GB_OK;
    }
    c = r->cache[0].used <= r->cache[1].used ? &r->cache[0] : &r->cache[1];
    const size_t BR = r->block_rows;
    if (c->vals == NULL && (c->vals = malloc(BR * r->nsel * sizeof *c->vals)) == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    c->block = SIZE_MAX;
    const size_t first = b * BR, want = r->rows - first < BR ? r->rows - first : BR;
    if (fseeko(r->fp, r->marks[b].offset, SEEK_SET) != 0)
        return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno));
    size_t lineno = r->marks[b].line - 1, k = 0;
    char *t;
    off_t at;
    int got = 1;
    while (k < want && (got = next_line(r, &t, &lineno, &at)) == 1) {
        if (*t == '#')
            continue;
        double time = 0.0;
        if (parse_fields(r, t, lineno, &time, c->vals + k, BR) != GB_OK)
            return gb_error_prefix("'%s' changed since it was opened: ", r->path);
        k++;
    }
    if (got < 0)
        return got;
    if (k < want)
        return gb_error_set(GB_EDATA, "'%s' changed since it was opened: %zu rows from row %zu, "
                            "expected %zu", r->path, k, first + 1, want);
    c->block = b;
    c->used = ++r->clock;
    *vals = c->vals;
    return GB_OK;
}

static int csv_read(gb_io_reader *base, size_t i, size_t o, double *out, size_t len)
{
    csv_reader *r = (csv_reader *)base;
    const size_t BR = r->block_rows;
    while (len > 0) {
        const size_t b = o / BR, k = o % BR, n = BR - k < len ? BR - k : len;
        const double *vals = NULL;
        int rc = load_block(r, b, &vals);
        if (rc != GB_OK)
            return rc;
        memcpy(out, vals + i * BR + k, n * sizeof *out);
        out += n;
        o += n;
        len -= n;
    }
    return GB_OK;
}

static void reader_free(csv_reader *r)
{
    for (size_t i = 0; r->cols != NULL && i < r->ncols; i++)
        free(r->cols[i].name);
    free(r->cols);
    for (size_t k = 0; k < r->ndirs; k++) {
        free(r->dirs[k].key);
        free(r->dirs[k].value);
    }
    free(r->dirs);
    gb_name_index_free(&r->index);
    for (size_t b = 0; b < r->nmarks; b++)
        free(r->marks[b].kept);
    free(r->marks);
    free(r->scratch);
    free(r->line);
    free(r->cache[0].vals);
    free(r->cache[1].vals);
    free(r->base.ch);
    free(r->path_copy);
    if (r->fp != NULL)
        fclose(r->fp);
}

static void csv_close(gb_io_reader *base)
{
    csv_reader *r = (csv_reader *)base;
    reader_free(r);
    free(r);
}

static const gb_io_reader_ops csv_ops = { .close = csv_close, .read = csv_read, .meta = csv_meta };

static gb_io_reader *open_csv(const char *path, off_t size, const gb_read_options *opt)
{
    (void)size;
    csv_reader *r = calloc(1, sizeof *r);
    if (r == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    r->cache[0].block = r->cache[1].block = SIZE_MAX;
    r->opt = opt;
    int rc = GB_OK;
    if ((r->path_copy = strdup(path)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    r->path = r->path_copy != NULL ? r->path_copy : path;
    if (rc == GB_OK && (r->fp = fopen(path, "r")) == NULL)
        rc = gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    if (rc == GB_OK)
        rc = scan(r);
    if (rc == GB_OK)
        rc = check_grid(r);
    gb_channel *ch = NULL;
    if (rc == GB_OK && (ch = calloc(r->nsel ? r->nsel : 1, sizeof *ch)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 1; rc == GB_OK && i < r->ncols; i++)
        if (r->cols[i].selected)
            ch[r->cols[i].slot] = (gb_channel){ .name = r->cols[i].name, .unit = "",
                                                .sample_rate = r->rate, .ppr = 0,
                                                .length = r->rows, .data = NULL };
    r->base = (gb_io_reader){ .ops = &csv_ops, .n = r->nsel, .ch = ch };
    if (rc == GB_OK)
        rc = apply_directives(r, ch);
    r->opt = NULL;   /* the caller's, valid during the open only */
    if (rc != GB_OK) {
        csv_close(&r->base);
        return NULL;
    }
    return &r->base;
}

/* ---- writing ---- */

static int bad_text(const char *s)
{
    return strpbrk(s, "\r\n") != NULL;
}

/* The channels (one rate and length, names that can be columns, units without line
 * breaks). */
static int check_channels(const gb_channel *ch, size_t n, const char *path)
{
    if (n == 0)
        return gb_error_set(GB_EINVAL, "cannot write '%s': a CSV recording needs at least one channel", path);
    const gb_channel *c0 = &ch[0];
    for (size_t i = 0; i < n; i++) {
        const gb_channel *c = &ch[i];
        if (c->sample_rate != c0->sample_rate || c->length != c0->length)
            return gb_error_set(GB_EINVAL, "cannot write '%s' as CSV: channel '%s' (%g Hz, %zu samples) "
                                "and '%s' (%g Hz, %zu samples) differ; CSV needs one rate and length "
                                "(write HDF5 instead)", path, c0->name, c0->sample_rate, c0->length,
                                c->name, c->sample_rate, c->length);
        size_t len = strlen(c->name);
        if (len == 0 || strpbrk(c->name, ",\"=\r\n") != NULL || c->name[0] == '#' ||
            isspace((unsigned char)c->name[0]) || isspace((unsigned char)c->name[len - 1]) ||
            strcmp(c->name, "time_s") == 0)
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel name '%s' cannot be a CSV column "
                                "(no ',', '\"', '=', line breaks, edge blanks or leading '#')", path, c->name);
        if (bad_text(c->unit))
            return gb_error_set(GB_EINVAL, "cannot write '%s': the unit of '%s' has a line break", path, c->name);
        if (!(isfinite(c->sample_rate) && c->sample_rate > 0.0))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has a sample rate of %g Hz",
                                path, c->name, c->sample_rate);
    }
    return GB_OK;
}

static int check_meta(const gb_recording *rec, const char *path)
{
    for (size_t i = 0; rec != NULL && i < gb_recording_meta_count(rec); i++) {
        const char *key = gb_recording_meta_key(rec, i, NULL);
        size_t len = strlen(key);
        if (len == 0 || strpbrk(key, "=\r\n") != NULL || isspace((unsigned char)key[0]) ||
            isspace((unsigned char)key[len - 1]))
            return gb_error_set(GB_EINVAL, "cannot write '%s': metadata key '%s' cannot go in a CSV "
                                "comment (no '=', line breaks or edge blanks)", path, key);
    }
    return GB_OK;
}

static void write_quoted(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; *s; s++) {
        switch (*s) {
        case '"': fputs("\\\"", fp); break;
        case '\\': fputs("\\\\", fp); break;
        case '\n': fputs("\\n", fp); break;
        case '\r': fputs("\\r", fp); break;
        case '\t': fputs("\\t", fp); break;
        default: fputc(*s, fp);
        }
    }
    fputc('"', fp);
}

/* The trailer: the CRC-32 of every byte written so far, read back from the temporary
 * file (docs/io.md "Checksums and corruption"). */
static int append_checksum(FILE *fp, const char *path)
{
    if (fflush(fp) != 0 || ferror(fp))
        return gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    off_t len = ftello(fp);
    uint32_t crc = 0;
    int rc = len < 0 ? gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno))
                     : gb_io_crc32_fd(fileno(fp), len, path, &crc);
    if (rc != GB_OK)
        return rc;
    fprintf(fp, GB_IO_CSV_SUM_PREFIX "%08" PRIx32 "\n", crc);
    return GB_OK;
}

/* Everything before the rows: the directives, the metadata (rec may be NULL), the
 * header row. */
static void write_head(FILE *fp, const gb_channel *ch, size_t n, const gb_recording *rec)
{
    fprintf(fp, "# gearbench-recording csv, version 1\n" GB_IO_CSV_SUM_DIRECTIVE "\n"
            "# sample_rate_hz = %.17g\n", ch[0].sample_rate);
    for (size_t i = 0; i < n; i++) {
        if (ch[i].unit[0] != '\0')
            fprintf(fp, "# unit %s = %s\n", ch[i].name, ch[i].unit);
        if (ch[i].ppr > 0)
            fprintf(fp, "# ppr %s = %d\n", ch[i].name, ch[i].ppr);
    }
    for (size_t i = 0; rec != NULL && i < gb_recording_meta_count(rec); i++) {
        int is_number;
        const char *key = gb_recording_meta_key(rec, i, &is_number);
        fprintf(fp, "# meta %s = ", key);
        if (is_number) {
            double v;
            gb_recording_get_meta_number(rec, key, &v);
            fprintf(fp, "%.17g\n", v);
        } else {
            const char *s;
            gb_recording_get_meta_string(rec, key, &s);
            write_quoted(fp, s);
            fputc('\n', fp);
        }
    }
    fputs("time_s", fp);
    for (size_t i = 0; i < n; i++)
        fprintf(fp, ",%s", ch[i].name);
    fputc('\n', fp);
}

/* Rows [first, first + m): x[i][k] is channel i's sample first + k. */
static void write_rows(FILE *fp, double rate, size_t n, size_t first, size_t m, const double *const *x)
{
    const double dt = 1.0 / rate;
    for (size_t k = 0; k < m && !ferror(fp); k++) {
        fprintf(fp, "%.17g", (double)(first + k) * dt);
        for (size_t i = 0; i < n; i++)
            fprintf(fp, ",%.17g", x[i][k]);
        fputc('\n', fp);
    }
}

static int write_csv(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    (void)opt;
    size_t n = gb_recording_count(rec);
    gb_channel *ch = calloc(n ? n : 1, sizeof *ch);
    const double **x = calloc(n ? n : 1, sizeof *x);
    if (ch == NULL || x == NULL) {
        free(ch);
        free(x);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < n; i++) {
        gb_recording_channel(rec, i, &ch[i]);
        x[i] = ch[i].data;
    }
    int rc = check_channels(ch, n, path);
    if (rc == GB_OK)
        rc = check_meta(rec, path);
    gb_atomic_file *af = rc == GB_OK ? gb_atomic_open(path) : NULL;
    if (rc == GB_OK && af == NULL)
        rc = gb_error_code();
    if (rc == GB_OK) {
        FILE *fp = gb_atomic_stream(af);
        write_head(fp, ch, n, rec);
        write_rows(fp, ch[0].sample_rate, n, 0, ch[0].length, x);
        rc = append_checksum(fp, path);
    }
    free(ch);
    free(x);
    if (rc != GB_OK) {
        gb_atomic_abort(af);
        return rc;
    }
    return gb_atomic_commit(af);
}

/* ---- writing a row at a time (gb_recording_writer) ----
 * The rows go to an unnamed temporary file beside the output (O_TMPFILE: nothing is
 * left behind whatever happens), because the metadata, which comes last, goes before
 * them; finish writes the head, copies the rows after it (copy_file_range: in the
 * kernel, no copy through memory) and the trailer. The bytes are those of write_csv. */
typedef struct csv_rows {
    char *path;
    const gb_channel *ch;   /* the writer's, valid until finish */
    size_t n;
    FILE *body;
} csv_rows;

static void csv_rows_free(csv_rows *c)
{
    if (c->body != NULL)
        fclose(c->body);
    free(c->path);
    free(c);
}

static int csv_rows_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                          size_t n)
{
    (void)opt;
    int rc = check_channels(ch, n, path);
    if (rc != GB_OK)
        return rc;
    /* refuse an output that cannot be created before the rows are made */
    gb_atomic_file *probe = gb_atomic_open(path);
    if (probe == NULL)
        return gb_error_code();
    gb_atomic_abort(probe);
    csv_rows *c = calloc(1, sizeof *c);
    if (c == NULL || (c->path = strdup(path)) == NULL) {
        free(c);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    c->ch = ch;
    c->n = n;
    if ((c->body = gb_io_unnamed_beside(path)) == NULL) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot create a temporary file beside '%s': %s", path,
                          strerror(errno));
        csv_rows_free(c);
        return rc;
    }
    *ctx = c;
    return GB_OK;
}

static int csv_rows_rows(void *ctx, size_t first, size_t m, const double *const *x)
{
    csv_rows *c = ctx;
    write_rows(c->body, c->ch[0].sample_rate, c->n, first, m, x);
    if (ferror(c->body))
        return gb_error_set(GB_EIO, "cannot write '%s': %s", c->path, strerror(errno));
    return GB_OK;
}

static int csv_rows_finish(void *ctx, const gb_recording *meta)
{
    csv_rows *c = ctx;
    int rc = check_meta(meta, c->path);
    if (rc == GB_OK && (fflush(c->body) != 0 || ferror(c->body)))
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", c->path, strerror(errno));
    off_t len = rc == GB_OK ? ftello(c->body) : 0;
    if (rc == GB_OK && len < 0)
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", c->path, strerror(errno));
    gb_atomic_file *af = rc == GB_OK ? gb_atomic_open(c->path) : NULL;
    if (rc == GB_OK && af == NULL)
        rc = gb_error_code();
    if (rc == GB_OK) {
        FILE *fp = gb_atomic_stream(af);
        write_head(fp, c->ch, c->n, meta);
        if (fflush(fp) != 0 || ferror(fp))
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", c->path, strerror(errno));
        if (rc == GB_OK)
            rc = gb_io_copy_fd(fileno(c->body), fileno(fp), len, c->path, NULL);
        if (rc == GB_OK)
            rc = append_checksum(fp, c->path);
    }
    if (rc == GB_OK)
        rc = gb_atomic_commit(af);
    else
        gb_atomic_abort(af);
    csv_rows_free(c);
    return rc;
}

static void csv_rows_abort(void *ctx)
{
    csv_rows_free(ctx);
}

const gb_io_row_format gb_io_csv_rows = {
    .begin = csv_rows_begin,
    .rows = csv_rows_rows,
    .finish = csv_rows_finish,
    .abort = csv_rows_abort,
};

/* ---- the driver ---- */

/* A CSV recording header (after '#' comment lines): the first field of the first
 * other line is `time_s`. */
static int probe_csv(const gb_io_probe *p)
{
    FILE *fp = fopen(p->path, "rb");
    if (fp == NULL)
        return 0;
    /* Comments may precede the header; 64 KiB of them is plenty. */
    static _Thread_local char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    size_t i = 0;
    if (n >= 3 && memcmp(buf, "\xEF\xBB\xBF", 3) == 0)
        i = 3;
    while (i < n) {
        if (buf[i] == '#' || buf[i] == '\r' || buf[i] == '\n') {
            const char *nl = memchr(buf + i, '\n', n - i);
            if (nl == NULL)
                return 0;
            i = (size_t)(nl - buf) + 1;
            continue;
        }
        while (i < n && (buf[i] == ' ' || buf[i] == '\t'))
            i++;
        if (buf[i] == '"')
            i++;
        if (n - i < 6 || memcmp(buf + i, "time_s", 6) != 0)
            return 0;
        char c = buf[i + 6];
        return c == ',' || c == '"' || c == '\r' || c == '\n' || c == ' ' || c == '\t' || c == '\0';
    }
    return 0;
}

static const char *const csv_extensions[] = { ".csv", NULL };

const gb_io_driver gb_io_driver_csv = {
    .name = "csv",
    .format = GB_FORMAT_CSV,
    .what = "CSV with a time_s header",
    .probe = probe_csv,
    .open = open_csv,
    .write = write_csv,
    .extensions = csv_extensions,
};
