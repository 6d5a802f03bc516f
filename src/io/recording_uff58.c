/* Universal file dataset 58 (ASCII) and 58b (binary) time records, read and written
 * after the published "Universal File Format" description of dataset 58 (Function at
 * Nodal DOF: 11 header records, then the data) and of the binary 58b variant (a header
 * line giving byte order, floating-point format, the number of ASCII lines and the bytes
 * of data that follow). Each dataset 58 of function type 1 (time response) with even
 * abscissa spacing is one channel; every other dataset in the file is skipped. The data
 * are never held whole: binary data are read by seeking, ASCII data through an index of
 * line offsets (one every UFF_STEP values) built while the file is checked at open.
 * docs/io.md ("UFF dataset 58") states every rule this file applies. */
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "driver.h"
#include "recording_internal.h"
#include "checksum.h"
#include "column_writer.h"
#include "spool.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

enum {
    UFF_STEP = 4096,         /* values between two entries of an ASCII channel's index */
    UFF_CHUNK = 4096,        /* values converted per fread of binary data */
    UFF_ID_MAX = 80,         /* an ID line (record 1) */
    UFF_UNIT_MAX = 20,       /* an axis units label (records 8-11, 20A1) */
    UFF_NUM_MAX = 128        /* characters of one number */
};

/* ---- lines of the file, with their offsets ---- */

typedef struct uff_lines {
    FILE *fp;
    off_t pos;       /* offset of the next line */
    off_t start;     /* offset of the current line */
    char *buf;       /* the current line, without its line ending; NUL-terminated */
    size_t cap;
    size_t len;      /* bytes of the current line without the ending */
    long lineno;     /* 1-based number of the current line */
    int lost;        /* a binary block was skipped: line numbers no longer known */
} uff_lines;

/* 1: a line, 0: end of file, -1: read error (GB_EIO set). */
static int lines_next(uff_lines *L, const char *path)
{
    L->start = L->pos;
    errno = 0;
    ssize_t got = getline(&L->buf, &L->cap, L->fp);
    if (got < 0) {
        if (ferror(L->fp)) {
            gb_error_set(GB_EIO, "cannot read '%s': %s", path, strerror(errno ? errno : EIO));
            return -1;
        }
        L->len = 0;
        return 0;
    }
    L->pos += got;
    size_t n = (size_t)got;
    while (n > 0 && (L->buf[n - 1] == '\n' || L->buf[n - 1] == '\r'))
        n--;
    L->buf[n] = '\0';
    L->len = n;
    L->lineno++;
    return 1;
}

static int lines_seek(uff_lines *L, off_t off, const char *path)
{
    if (fseeko(L->fp, off, SEEK_SET) != 0)
        return gb_error_set(GB_EIO, "cannot seek in '%s': %s", path, strerror(errno));
    L->pos = off;
    return GB_OK;
}

static int is_blank(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isspace((unsigned char)s[i]))
            return 0;
    return 1;
}

/* The start/end record: "-1" right-justified in the first six columns (blanks may
 * follow, as writers pad records to 80 columns). */
static int is_delim(const char *s, size_t n)
{
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        n--;
    if (n < 2 || n > 6 || s[n - 2] != '-' || s[n - 1] != '1')
        return 0;
    for (size_t i = 0; i + 2 < n; i++)
        if (s[i] != ' ')
            return 0;
    return 1;
}

/* The identifier record: the dataset number in the first columns, "b" after it for a
 * binary dataset. 1 and *number, *binary, *rest (what follows the number) when it is one. */
static int dataset_number(const char *s, size_t n, long *number, int *binary, size_t *rest)
{
    size_t i = 0;
    while (i < n && s[i] == ' ')
        i++;
    size_t d = i;
    long v = 0;
    while (i < n && isdigit((unsigned char)s[i]) && i - d < 7)
        v = v * 10 + (s[i++] - '0');
    if (i == d || i - d > 6)
        return 0;
    int b = 0;
    if (i < n && (s[i] == 'b' || s[i] == 'B')) {
        b = 1;
        i++;
    }
    if (i < n && !isspace((unsigned char)s[i]))
        return 0;
    *number = v;
    *binary = b;
    *rest = i;
    return 1;
}

/* ---- Fortran numbers ---- */

/* One real number in Fortran E/D/F notation, free or in touching fixed-width fields:
 * [sign] digits [. digits] [(E|D|Q) [sign] digits | sign digits], or NaN / Inf.
 * Returns 1 (a number spans [*tok, *next)), 0 (only blanks left), -1 (not a number;
 * *tok marks it). */
static int scan_real(const char *s, const char *end, const char **tok, const char **next)
{
    while (s < end && isspace((unsigned char)*s))
        s++;
    *tok = s;
    if (s == end)
        return 0;
    const char *p = s;
    if (*p == '+' || *p == '-')
        p++;
    if (end - p >= 3 && (strncasecmp(p, "nan", 3) == 0 || strncasecmp(p, "inf", 3) == 0)) {
        p += 3;
        if (end - p >= 5 && strncasecmp(p, "inity", 5) == 0)
            p += 5;
        if (p < end && !isspace((unsigned char)*p))
            return -1;
        *next = p;
        return 1;
    }
    size_t digits = 0;
    int dot = 0;
    while (p < end && isdigit((unsigned char)*p)) {
        p++;
        digits++;
    }
    if (p < end && *p == '.') {
        dot = 1;
        p++;
        while (p < end && isdigit((unsigned char)*p)) {
            p++;
            digits++;
        }
    }
    if (digits == 0)
        return -1;
    const char *mant_end = p;
    if (p < end && strchr("EeDdQq", *p) != NULL) {
        p++;
        if (p < end && (*p == '+' || *p == '-'))
            p++;
        const char *e = p;
        while (p < end && isdigit((unsigned char)*p))
            p++;
        if (p == e)
            return -1;
    } else if (dot && p < end && (*p == '+' || *p == '-')) {
        /* Fortran drops the E of a three-digit exponent: 1.234567-100 */
        const char *e = p + 1, *q = e;
        while (q < end && isdigit((unsigned char)*q))
            q++;
        if (q > e && (q == end || isspace((unsigned char)*q) || *q == '+' || *q == '-'))
            p = q;
        else
            p = mant_end;   /* the sign starts the next field */
    }
    /* a number ends at a blank, the end, or the sign of a touching field */
    if (p < end && !isspace((unsigned char)*p) && *p != '+' && *p != '-')
        return -1;
    *next = p;
    return 1;
}

/* The value of a token scan_real accepted; GB_EDATA when it is too long to be one. */
static int real_value(const char *tok, const char *end, double *v)
{
    size_t n = (size_t)(end - tok);
    char b[UFF_NUM_MAX + 2];
    if (n > UFF_NUM_MAX)
        return GB_EDATA;
    size_t k = 0;
    int seen_digit = 0, exp_done = 0;
    for (size_t i = 0; i < n; i++) {
        char c = tok[i];
        if (c == 'D' || c == 'd' || c == 'Q' || c == 'q') {
            c = 'E';
            exp_done = 1;
        } else if (c == 'E' || c == 'e') {
            exp_done = 1;
        } else if ((c == '+' || c == '-') && seen_digit && !exp_done) {
            b[k++] = 'E';   /* the exponent without its letter */
            exp_done = 1;
        }
        if (isdigit((unsigned char)c))
            seen_digit = 1;
        b[k++] = c;
    }
    b[k] = '\0';
    *v = strtod(b, NULL);
    return GB_OK;
}

/* One unit of the last digit printed in a token: what a writer that rounds or truncates
 * may have changed. */
static double last_digit_unit(const char *tok, const char *end)
{
    const char *p = tok;
    if (p < end && (*p == '+' || *p == '-'))
        p++;
    int frac = 0, in_frac = 0;
    while (p < end && (isdigit((unsigned char)*p) || *p == '.')) {
        if (*p == '.')
            in_frac = 1;
        else if (in_frac)
            frac++;
        p++;
    }
    long e = 0;
    if (p < end && strchr("EeDdQq", *p) != NULL)
        p++;
    if (p < end)
        e = strtol(p, NULL, 10);
    return pow(10.0, (double)(e - frac));
}

/* ---- fixed-column fields ---- */

/* Columns [a, b) of the line, blanks trimmed, into out[cap]. */
static void field_text(const char *s, size_t n, size_t a, size_t b, char *out, size_t cap)
{
    size_t k = 0;
    if (a < n) {
        if (b > n)
            b = n;
        while (a < b && isspace((unsigned char)s[a]))
            a++;
        while (b > a && isspace((unsigned char)s[b - 1]))
            b--;
        for (size_t i = a; i < b && k + 1 < cap; i++)
            out[k++] = s[i];
    }
    out[k] = '\0';
}

/* An integer in columns [a, b); blank is 0. 1 when it is one. */
static int field_long(const char *s, size_t n, size_t a, size_t b, long *v)
{
    char t[32];
    field_text(s, n, a, b, t, sizeof t);
    if (t[0] == '\0') {
        *v = 0;
        return 1;
    }
    char *e;
    errno = 0;
    long x = strtol(t, &e, 10);
    if (*e != '\0' || errno != 0)
        return 0;
    *v = x;
    return 1;
}

/* Whitespace-separated integers of a line (a free-format fallback): up to max. */
static size_t line_longs(const char *s, long *v, size_t max, int *all_ints)
{
    size_t k = 0;
    *all_ints = 1;
    const char *p = s;
    while (*p != '\0' && k < max) {
        while (isspace((unsigned char)*p))
            p++;
        if (*p == '\0')
            break;
        char *e;
        long x = strtol(p, &e, 10);
        if (e == p || (*e != '\0' && !isspace((unsigned char)*e))) {
            *all_ints = 0;
            while (*p != '\0' && !isspace((unsigned char)*p))
                p++;
            v[k++] = 0;
            continue;
        }
        v[k++] = x;
        p = e;
    }
    return k;
}

/* Text from the file as a channel name or unit: valid UTF-8 kept, anything else read as
 * Latin-1 (what older writers use for "m/s²"), control characters as '?'. */
static char *text_utf8(const char *s, size_t n)
{
    char *out = malloc(2 * n + 1);
    if (out == NULL)
        return NULL;
    size_t k = 0;
    for (size_t i = 0; i < n;) {
        unsigned char c = (unsigned char)s[i];
        size_t len = c < 0x80 ? 1 : (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 :
                     (c & 0xF8) == 0xF0 ? 4 : 0;
        int ok = len > 0 && i + len <= n && !(len == 2 && c < 0xC2);
        for (size_t j = 1; ok && j < len; j++)
            ok = ((unsigned char)s[i + j] & 0xC0) == 0x80;
        if (ok && len > 1) {
            memcpy(out + k, s + i, len);
            k += len;
            i += len;
        } else if (c < 0x20 || c == 0x7F) {
            out[k++] = '?';
            i++;
        } else if (c < 0x80) {
            out[k++] = (char)c;
            i++;
        } else {
            out[k++] = (char)(0xC0 | (c >> 6));
            out[k++] = (char)(0x80 | (c & 0x3F));
            i++;
        }
    }
    out[k] = '\0';
    return out;
}

static int is_none(const char *t)
{
    return t[0] == '\0' || strcasecmp(t, "NONE") == 0;
}

/* ---- the published code tables ---- */

static const char *function_type_name(long t)
{
    static const char *const names[] = {
        "general or unknown", "time response", "auto spectrum", "cross spectrum",
        "frequency response function", "transmissibility", "coherence", "auto correlation",
        "cross correlation", "power spectral density", "energy spectral density",
        "probability density function", "spectrum", "cumulative frequency distribution",
        "peaks valley", "stress/cycles", "strain/cycles", "orbit", "mode indicator function",
        "force pattern", "partial power", "partial coherence", "eigenvalue", "eigenvector",
        "shock response spectrum", "finite impulse response filter", "multiple coherence",
        "order function", "phase compensation"
    };
    return t >= 0 && t < (long)(sizeof names / sizeof names[0]) ? names[t] : "unknown";
}

/* Specific data types of records 8-11 (0-20 as published). */
static const char *data_type_name(long t)
{
    static const char *const names[] = {
        "unknown", "general", "stress", "strain", "4", "temperature", "heat flux", "7",
        "displacement", "reaction force", "10", "velocity", "acceleration", "excitation force",
        "14", "pressure", "mass", "time", "frequency", "rpm", "order"
    };
    return t >= 0 && t < (long)(sizeof names / sizeof names[0]) ? names[t] : "unknown";
}

/* "+X", "-RZ", "S" (scalar): record 6's direction codes. */
static void direction_label(long d, char *out, size_t cap)
{
    static const char *const axis[] = { "X", "Y", "Z", "RX", "RY", "RZ" };
    long a = d < 0 ? -d : d;
    if (d == 0)
        snprintf(out, cap, "S");
    else if (a <= 6)
        snprintf(out, cap, "%c%s", d < 0 ? '-' : '+', axis[a - 1]);
    else
        snprintf(out, cap, "%ld", d);
}

/* ---- the datasets found at open ---- */

typedef struct uff_mark {
    off_t off;       /* start of a data line */
    size_t first;    /* index of the line's first value */
} uff_mark;

typedef struct uff_set {
    size_t ordinal;       /* 1-based position among all datasets of the file */
    char *name, *unit;
    char *problem;        /* why this time record cannot be read (NULL: it can) */
    long node, dir;
    double start_s;       /* abscissa minimum, seconds */
    double rate;
    size_t n;
    int binary, swap;
    size_t esize;         /* 4 (single) or 8 (double) */
    off_t data_off;       /* binary: first byte; ASCII: first data line */
    uff_mark *marks;      /* ASCII: every UFF_STEP values */
    size_t n_marks;
    uff_mark cur;         /* ASCII: where the last read stopped (a line and its first index) */
} uff_set;

typedef struct uff_reader {
    gb_io_reader base;
    char *path;
    FILE *fp;
    uff_set *sets;        /* the selected channels, [base.n] */
    uff_lines L;          /* ASCII reads */
} uff_reader;

typedef struct uff_scan {
    const char *path;
    off_t size;
    uff_lines L;
    int seen_binary;
    uff_set *sets;        /* every dataset 58 of function type 1 */
    size_t n_sets, cap_sets;
    size_t n_datasets;    /* every dataset */
    size_t other_types[29 + 1];   /* datasets 58 of other function types (29: unknown) */
    long numbers[8];      /* dataset numbers other than 58, first few */
    size_t n_numbers;
} uff_scan;

static void set_free(uff_set *s)
{
    free(s->name);
    free(s->unit);
    free(s->problem);
    free(s->marks);
}

/* "line N" while lines are countable, else "byte N". */
static const char *where(const uff_lines *L, char *buf, size_t cap)
{
    if (!L->lost)
        snprintf(buf, cap, "line %ld", L->lineno);
    else
        snprintf(buf, cap, "byte %lld", (long long)L->start);
    return buf;
}

static int truncated(uff_scan *S, size_t ordinal, const char *what)
{
    return gb_error_set(GB_EDATA, "'%s': dataset #%zu is truncated: the file ends %s", S->path,
                        ordinal, what);
}

/* Lines up to and including the closing "-1". */
static int skip_to_delim(uff_scan *S, size_t ordinal)
{
    for (;;) {
        int r = lines_next(&S->L, S->path);
        if (r < 0)
            return GB_EIO;
        if (r == 0)
            return truncated(S, ordinal, "before its closing '    -1' record");
        if (is_delim(S->L.buf, S->L.len))
            return GB_OK;
    }
}

/* After the data: blank lines, then the closing "-1". */
static int expect_delim(uff_scan *S, const uff_set *s)
{
    for (;;) {
        int r = lines_next(&S->L, S->path);
        if (r < 0)
            return GB_EIO;
        if (r == 0)
            return truncated(S, s->ordinal, "before its closing '    -1' record");
        if (is_delim(S->L.buf, S->L.len))
            return GB_OK;
        if (!is_blank(S->L.buf, S->L.len)) {
            char w[48];
            return gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu ('%s'): more values than the %zu "
                                "record 7 announces (%s)", S->path, s->ordinal, s->name, s->n,
                                where(&S->L, w, sizeof w));
        }
    }
}

/* The ASCII data of a readable time record: every value checked and counted, the index
 * of line offsets built, then the closing "-1". */
static int scan_ascii_data(uff_scan *S, uff_set *s)
{
    size_t count = 0;
    size_t cap = 0;
    char w[48];
    while (count < s->n) {
        int r = lines_next(&S->L, S->path);
        if (r < 0)
            return GB_EIO;
        if (r == 0 || is_delim(S->L.buf, S->L.len))
            return gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu ('%s') is truncated: record 12 "
                                "holds %zu of the %zu values record 7 announces", S->path,
                                s->ordinal, s->name, count, s->n);
        if (s->n_marks == 0 || count / UFF_STEP > s->marks[s->n_marks - 1].first / UFF_STEP) {
            if (s->n_marks == cap) {
                size_t nc = cap ? 2 * cap : 16;
                uff_mark *m = realloc(s->marks, nc * sizeof *m);
                if (m == NULL)
                    return gb_error_set(GB_ENOMEM, "out of memory indexing '%s'", S->path);
                s->marks = m;
                cap = nc;
            }
            s->marks[s->n_marks++] = (uff_mark){ S->L.start, count };
        }
        const char *p = S->L.buf, *end = S->L.buf + S->L.len, *tok, *next;
        int k;
        while ((k = scan_real(p, end, &tok, &next)) != 0) {
            if (k < 0 || next - tok > UFF_NUM_MAX) {
                const char *e = tok;
                while (e < end && !isspace((unsigned char)*e) && e - tok < 24)
                    e++;
                return gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu ('%s'): '%.*s' is not a "
                                    "number (record 12, %s)", S->path, s->ordinal, s->name,
                                    (int)(e - tok), tok, where(&S->L, w, sizeof w));
            }
            if (count == s->n)
                return gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu ('%s'): more values than "
                                    "the %zu record 7 announces (%s)", S->path, s->ordinal,
                                    s->name, s->n, where(&S->L, w, sizeof w));
            count++;
            p = next;
        }
    }
    return expect_delim(S, s);
}

/* Records 8 (abscissa) and 9 (ordinate): specific data type and units label. */
static int axis_record(const char *s, size_t n, long *type, char *unit, size_t cap)
{
    if (field_long(s, n, 0, 10, type)) {
        field_text(s, n, 47, n, unit, cap);
        return 1;
    }
    /* free format: type first, units last (labels without blanks) */
    long v[8];
    int ints;
    if (line_longs(s, v, 1, &ints) != 1 || !ints)
        return 0;
    *type = v[0];
    const char *e = s + n;
    while (e > s && isspace((unsigned char)e[-1]))
        e--;
    const char *b = e;
    while (b > s && !isspace((unsigned char)b[-1]))
        b--;
    size_t k = 0;
    int tokens = 0;
    for (const char *p = s; *p; ) {
        while (isspace((unsigned char)*p))
            p++;
        if (*p == '\0')
            break;
        tokens++;
        while (*p && !isspace((unsigned char)*p))
            p++;
    }
    if (tokens >= 6)
        for (const char *p = b; p < e && k + 1 < cap; p++)
            unit[k++] = *p;
    unit[k] = '\0';
    return 1;
}

/* How many seconds one abscissa unit is for a time axis, or 0 with *why naming the axis
 * when it is not time. */
static double abscissa_seconds(long type, const char *unit, char *why, size_t cap)
{
    static const char *const secs[] = { "s", "sec", "secs", "second", "seconds", "(s)", "[s]" };
    static const char *const ms[] = { "ms", "msec", "millisecond", "milliseconds" };
    int none = is_none(unit);
    double scale = none ? 1.0 : 0.0;
    for (size_t i = 0; !none && i < sizeof secs / sizeof secs[0]; i++)
        if (strcasecmp(unit, secs[i]) == 0)
            scale = 1.0;
    for (size_t i = 0; !none && i < sizeof ms / sizeof ms[0]; i++)
        if (strcasecmp(unit, ms[i]) == 0)
            scale = 1e-3;
    if (type != 0 && type != 1 && type != 17) {
        snprintf(why, cap, "its abscissa (record 8) is %s (specific data type %ld), not time",
                 data_type_name(type), type);
        return 0.0;
    }
    if (scale == 0.0)
        snprintf(why, cap, "its abscissa (record 8) is in '%s', not seconds", unit);
    return scale;
}

/* The rate from the increment printed in record 7: 1/dx, or the whole number of hertz
 * nearest it when that lies within one unit of dx's last printed digit (writers round
 * or truncate it). */
static double rate_from_increment(double dx_s, double unit_s)
{
    double raw = 1.0 / dx_s;
    if (!(unit_s > 0.0) || !(dx_s - unit_s > 0.0))
        return raw;
    double lo = 1.0 / (dx_s + unit_s), hi = 1.0 / (dx_s - unit_s), k = nearbyint(raw);
    return k >= 1.0 && k >= lo && k <= hi ? k : raw;
}

static int add_problem(uff_set *s, const char *fmt, const char *a)
{
    char b[256];
    snprintf(b, sizeof b, fmt, a);
    s->problem = strdup(b);
    return s->problem != NULL ? GB_OK : gb_error_set(GB_ENOMEM, "out of memory");
}

/* One dataset 58 or 58b after its identifier record (rest: the identifier line's fields
 * after "58b"). */
static int scan_58(uff_scan *S, int binary, const char *rest, size_t ordinal)
{
    long order = 0, fp_format = 0, n_ascii = 11, n_bytes = 0;
    if (binary) {
        long v[8];
        int ints;
        size_t k = line_longs(rest, v, 8, &ints);
        if (k < 4 || !ints)
            return gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu: the binary header '%s' lacks "
                                "byte order, floating-point format, ASCII lines and byte count",
                                S->path, ordinal, S->L.buf);
        order = v[0];
        fp_format = v[1];
        n_ascii = v[2];
        n_bytes = v[3];
        if (n_ascii != 11)
            return gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu: the binary header announces %ld "
                                "ASCII lines, dataset 58 has 11", S->path, ordinal, n_ascii);
        if (n_bytes < 0)
            return gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu: negative byte count %ld",
                                S->path, ordinal, n_bytes);
    }
    /* records 1 to 11 */
    char *rec[11] = { NULL };
    size_t len[11] = { 0 };
    int rc = GB_OK;
    for (int r = 0; r < 11 && rc == GB_OK; r++) {
        int got = lines_next(&S->L, S->path);
        if (got < 0)
            rc = GB_EIO;
        else if (got == 0 || is_delim(S->L.buf, S->L.len))
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu is truncated: it ends in record %d "
                              "of its 11 header records", S->path, ordinal, r + 1);
        else if ((rec[r] = malloc(S->L.len + 1)) == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        else {
            memcpy(rec[r], S->L.buf, S->L.len + 1);
            len[r] = S->L.len;
        }
    }
    uff_set s = { .ordinal = ordinal, .binary = binary };
    long ftype = 0;
    if (rc == GB_OK) {
        /* record 6: (2(I5,I10),2(1X,10A1,I10,I4)) */
        long node = 0, dir = 0;
        int ok = field_long(rec[5], len[5], 0, 5, &ftype);
        if (!ok || !field_long(rec[5], len[5], 41, 51, &node) ||
            !field_long(rec[5], len[5], 51, 55, &dir)) {
            /* free format: type, id, version, load case, entity, node, direction, ... */
            long v[10];
            int ints;
            size_t k = line_longs(rec[5], v, 10, &ints);
            char *e;
            long t = strtol(rec[5], &e, 10);
            if (!ok && e != rec[5] && (*e == '\0' || isspace((unsigned char)*e))) {
                ftype = t;
                ok = 1;
            }
            node = k == 10 ? v[5] : 0;
            dir = k == 10 ? v[6] : 0;
        }
        if (!ok)
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu: record 6 '%s' does not start with "
                              "a function type", S->path, ordinal, rec[5]);
        s.node = node;
        s.dir = dir;
    }
    int readable = rc == GB_OK && ftype == 1;
    if (rc == GB_OK && ftype != 1)
        S->other_types[ftype >= 0 && ftype < 29 ? ftype : 29]++;
    long ord_type = 0, n_values = 0, spacing = 0;
    double x0 = 0.0, dx = 0.0, dx_unit = 0.0;
    if (readable) {
        /* record 7: (3I10,3E13.5) — read as numbers, touching fields allowed */
        const char *p = rec[6], *end = rec[6] + len[6], *tok, *next;
        double v[6] = { 0 };
        int k = 0, got;
        while (k < 6 && (got = scan_real(p, end, &tok, &next)) == 1) {
            if (real_value(tok, next, &v[k]) != GB_OK)
                break;
            if (k == 4)
                dx_unit = last_digit_unit(tok, next);
            k++;
            p = next;
        }
        if (k < 5 || v[0] != floor(v[0]) || v[1] != floor(v[1]) || v[2] != floor(v[2]) ||
            v[1] < 0 || v[1] > 1e15 || fabs(v[0]) > 1e6 || fabs(v[2]) > 1e6)
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu: record 7 '%s' is not ordinate "
                              "type, count, spacing, abscissa minimum and increment", S->path,
                              ordinal, rec[6]);
        ord_type = (long)v[0];
        n_values = (long)v[1];
        spacing = (long)v[2];
        x0 = v[3];
        dx = v[4];
    }
    long xtype = 0, ytype = 0;
    char xunit[64], yunit[64];
    xunit[0] = yunit[0] = '\0';
    if (readable && rc == GB_OK) {
        if (!axis_record(rec[7], len[7], &xtype, xunit, sizeof xunit))
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu: record 8 '%s' does not start with "
                              "a data type", S->path, ordinal, rec[7]);
        else if (!axis_record(rec[8], len[8], &ytype, yunit, sizeof yunit))
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu: record 9 '%s' does not start with "
                              "a data type", S->path, ordinal, rec[8]);
    }
    if (readable && rc == GB_OK) {
        /* the name: ID line 1, else "node:direction" (made unique after the scan) */
        char id[UFF_ID_MAX + 1];
        field_text(rec[0], len[0], 0, len[0], id, sizeof id);
        if (is_none(id)) {
            char d[24];
            direction_label(s.dir, d, sizeof d);
            snprintf(id, sizeof id, "%ld:%s", s.node, d);
        }
        s.name = text_utf8(id, strlen(id));
        s.unit = text_utf8(is_none(yunit) ? "" : yunit, is_none(yunit) ? 0 : strlen(yunit));
        if (s.name == NULL || s.unit == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    if (readable && rc == GB_OK) {
        char why[160];
        double scale = 0.0;
        if (ord_type == 5 || ord_type == 6)
            rc = add_problem(&s, "its ordinate is complex (record 7 data type %s); a time signal "
                             "is real", ord_type == 5 ? "5" : "6");
        else if (ord_type != 2 && ord_type != 4)
            rc = add_problem(&s, "record 7's ordinate data type is %s, not 2 (real single) or 4 "
                             "(real double)", ord_type == 0 ? "0" : "not one the format defines");
        else if (spacing != 1)
            rc = add_problem(&s, "its abscissa spacing is %s (record 7): gearbench reads evenly "
                             "sampled records only", spacing == 0 ? "uneven" : "not 0 or 1");
        else if ((scale = abscissa_seconds(xtype, xunit, why, sizeof why)) == 0.0)
            rc = add_problem(&s, "%s", why);
        else if (!(dx > 0.0) || !isfinite(dx) || !isfinite(x0) || !isfinite(1.0 / (dx * scale)))
            rc = add_problem(&s, "its abscissa increment (record 7) %s is not a finite positive "
                             "time step", rec[6]);
        else {
            s.rate = rate_from_increment(dx * scale, dx_unit * scale);
            s.start_s = x0 * scale;
            s.n = (size_t)n_values;
            s.esize = ord_type == 2 ? 4 : 8;
        }
    }
    for (int r = 0; r < 11; r++)
        free(rec[r]);
    if (rc != GB_OK) {
        set_free(&s);
        return rc;
    }
    /* the data */
    const int usable = readable && s.problem == NULL;
    if (binary) {
        s.data_off = S->L.pos;
        if (order != 1 && order != 2)
            rc = usable ? gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu ('%s'): byte ordering %ld "
                                       "is not 1 (little endian) or 2 (big endian)", S->path,
                                       ordinal, s.name, order) : GB_OK;
        else if (fp_format != 2)
            rc = usable ? gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu ('%s'): floating-point "
                                       "format %ld is not 2 (IEEE 754); DEC VMS (1) and IBM (3) "
                                       "are not read", S->path, ordinal, s.name, fp_format) : GB_OK;
        if (rc == GB_OK && (off_t)n_bytes > S->size - s.data_off)
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu is truncated: its header announces "
                              "%ld bytes of data, the file has %lld after the header", S->path,
                              ordinal, n_bytes, (long long)(S->size - s.data_off));
        if (rc == GB_OK && usable && (double)s.n * (double)s.esize > (double)n_bytes)
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58b #%zu ('%s'): %zu values of %zu bytes "
                              "need %.0f bytes, the header announces %ld", S->path, ordinal,
                              s.name, s.n, s.esize, (double)s.n * (double)s.esize, n_bytes);
        if (rc == GB_OK) {
            uint16_t one = 1;
            int little = *(const uint8_t *)&one == 1;
            s.swap = (order == 1) != little;
            S->seen_binary = 1;
            S->L.lost = 1;
            rc = lines_seek(&S->L, s.data_off + (off_t)n_bytes, S->path);
        }
        /* the closing record follows the data at once (no line ending between) */
        if (rc == GB_OK)
            rc = skip_to_delim(S, ordinal);
    } else if (usable) {
        s.data_off = S->L.pos;
        rc = scan_ascii_data(S, &s);
    } else {
        rc = skip_to_delim(S, ordinal);
    }
    if (rc == GB_OK && readable) {
        if (S->n_sets == S->cap_sets) {
            size_t nc = S->cap_sets ? 2 * S->cap_sets : 8;
            uff_set *m = realloc(S->sets, nc * sizeof *m);
            if (m == NULL)
                rc = gb_error_set(GB_ENOMEM, "out of memory");
            else {
                S->sets = m;
                S->cap_sets = nc;
            }
        }
        if (rc == GB_OK) {
            s.cur = s.n_marks ? s.marks[0] : (uff_mark){ s.data_off, 0 };
            S->sets[S->n_sets++] = s;
            return GB_OK;
        }
    }
    set_free(&s);
    return rc;
}

/* A dataset that is not 58: its lines up to the closing "-1", or for a binary one
 * ("NNNNb", the same header form as 58b) its ASCII lines and bytes, then the "-1". */
static int skip_other(uff_scan *S, long number, int binary, const char *rest, size_t ordinal)
{
    int seen = 0;
    for (size_t i = 0; i < S->n_numbers; i++)
        seen |= S->numbers[i] == number;
    if (!seen && S->n_numbers < sizeof S->numbers / sizeof S->numbers[0])
        S->numbers[S->n_numbers++] = number;
    if (!binary)
        return skip_to_delim(S, ordinal);
    long v[8];
    int ints;
    size_t k = line_longs(rest, v, 8, &ints);
    if (k < 4 || !ints || v[2] < 0 || v[3] < 0)
        return gb_error_set(GB_EDATA, "'%s': binary dataset %ld #%zu: the header '%s' lacks its "
                            "ASCII line and byte counts", S->path, number, ordinal, S->L.buf);
    for (long i = 0; i < v[2]; i++) {
        int r = lines_next(&S->L, S->path);
        if (r < 0)
            return GB_EIO;
        if (r == 0)
            return truncated(S, ordinal, "in its ASCII header");
    }
    if ((off_t)v[3] > S->size - S->L.pos)
        return gb_error_set(GB_EDATA, "'%s': binary dataset %ld #%zu is truncated: its header "
                            "announces %ld bytes, the file has %lld", S->path, number, ordinal,
                            v[3], (long long)(S->size - S->L.pos));
    S->seen_binary = 1;
    S->L.lost = 1;
    int rc = lines_seek(&S->L, S->L.pos + (off_t)v[3], S->path);
    return rc == GB_OK ? skip_to_delim(S, ordinal) : rc;
}

static int scan_file(uff_scan *S)
{
    size_t ordinal = 0;
    char w[48];
    for (;;) {
        int r = lines_next(&S->L, S->path);
        if (r < 0)
            return GB_EIO;
        if (r == 0)
            return GB_OK;
        if (is_blank(S->L.buf, S->L.len))
            continue;
        if (!is_delim(S->L.buf, S->L.len))
            return gb_error_set(ordinal == 0 ? GB_ENOINPUT : GB_EDATA, "'%s': %s is not the "
                                "'    -1' that starts a dataset of a universal file", S->path,
                                where(&S->L, w, sizeof w));
        do {
            r = lines_next(&S->L, S->path);
        } while (r == 1 && is_blank(S->L.buf, S->L.len));
        if (r < 0)
            return GB_EIO;
        if (r == 0)
            return GB_OK;   /* a closing "-1" too many at the end */
        long number;
        int binary;
        size_t rest;
        if (!dataset_number(S->L.buf, S->L.len, &number, &binary, &rest))
            return gb_error_set(GB_EDATA, "'%s': %s: '%.40s' is not a dataset number", S->path,
                                where(&S->L, w, sizeof w), S->L.buf);
        ordinal++;
        S->n_datasets = ordinal;
        int rc = number == 58 ? scan_58(S, binary, S->L.buf + rest, ordinal)
                              : skip_other(S, number, binary, S->L.buf + rest, ordinal);
        if (rc != GB_OK)
            return rc;
    }
}

/* Why a file has nothing to read: the datasets it has instead. */
static int nothing_to_read(const uff_scan *S)
{
    char list[400];
    size_t used = 0;
    list[0] = '\0';
    for (size_t t = 0; t < 30; t++) {
        if (S->other_types[t] == 0 || used >= sizeof list)
            continue;
        int wr = t < 29 ? snprintf(list + used, sizeof list - used, "%s%zu of type %zu (%s)",
                                   used ? ", " : "", S->other_types[t], t, function_type_name((long)t))
                        : snprintf(list + used, sizeof list - used, "%s%zu of an unknown type",
                                   used ? ", " : "", S->other_types[t]);
        if (wr > 0)
            used += (size_t)wr;
    }
    if (used > 0)
        return gb_error_set(GB_EDATA, "'%s': no time record in this universal file: gearbench reads "
                            "dataset 58 of function type 1 (time response); its datasets 58 are %s",
                            S->path, list);
    char nums[120];
    used = 0;
    nums[0] = '\0';
    for (size_t i = 0; i < S->n_numbers && used < sizeof nums; i++) {
        int wr = snprintf(nums + used, sizeof nums - used, "%s%ld", i ? ", " : "", S->numbers[i]);
        if (wr > 0)
            used += (size_t)wr;
    }
    return gb_error_set(GB_EDATA, "'%s': no time record in this universal file: it has no dataset "
                        "58 (datasets found: %s)", S->path, used ? nums : "none");
}

/* Unique names: a name met before gets "#2", "#3", ... in file order (the k-th dataset
 * of one name tries "#k" first, so many repeats stay quadratic, not cubic). */
static int unique_names(uff_scan *S)
{
    const size_t n = S->n_sets;
    char **base = calloc(n ? n : 1, sizeof *base);
    int rc = base != NULL ? GB_OK : gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t j = 0; rc == GB_OK && j < n; j++)
        if ((base[j] = strdup(S->sets[j].name)) == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t j = 1; rc == GB_OK && j < n; j++) {
        size_t prior = 0;
        int clash = 0;
        for (size_t i = 0; i < j; i++) {
            prior += strcmp(base[i], base[j]) == 0;
            clash |= strcmp(S->sets[i].name, base[j]) == 0;
        }
        if (!clash && prior == 0)
            continue;
        size_t bl = strlen(base[j]);
        char *name = malloc(bl + 24);
        if (name == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            break;
        }
        for (size_t k = prior + 1 > 2 ? prior + 1 : 2;; k++) {
            snprintf(name, bl + 24, "%s#%zu", base[j], k);
            clash = 0;
            for (size_t i = 0; i < n && !clash; i++)
                clash = i != j && strcmp(S->sets[i].name, name) == 0;
            if (!clash)
                break;
        }
        free(S->sets[j].name);
        S->sets[j].name = name;
    }
    for (size_t j = 0; base != NULL && j < n; j++)
        free(base[j]);
    free(base);
    return rc;
}

/* ---- the reader ---- */

static void uff_close(gb_io_reader *r)
{
    uff_reader *u = (uff_reader *)r;
    for (size_t i = 0; i < u->base.n; i++)
        set_free(&u->sets[i]);
    free(u->sets);
    free(u->base.ch);
    free(u->L.buf);
    if (u->fp != NULL)
        fclose(u->fp);
    free(u->path);
    free(u);
}

static int read_binary(uff_reader *u, const uff_set *s, size_t o, double *out, size_t len)
{
    unsigned char buf[UFF_CHUNK * 8];
    if (fseeko(u->fp, s->data_off + (off_t)(o * s->esize), SEEK_SET) != 0)
        return gb_error_set(GB_EIO, "cannot seek in '%s': %s", u->path, strerror(errno));
    while (len > 0) {
        size_t m = len < UFF_CHUNK ? len : UFF_CHUNK;
        if (fread(buf, s->esize, m, u->fp) != m)
            return gb_error_set(ferror(u->fp) ? GB_EIO : GB_EDATA, "'%s': channel '%s' ends early "
                                "(the file changed since it was opened?)", u->path, s->name);
        for (size_t k = 0; k < m; k++) {
            unsigned char *b = buf + k * s->esize;
            if (s->swap)
                for (size_t a = 0, z = s->esize - 1; a < z; a++, z--) {
                    unsigned char t = b[a];
                    b[a] = b[z];
                    b[z] = t;
                }
            if (s->esize == 4) {
                float f;
                memcpy(&f, b, 4);
                out[k] = (double)f;
            } else {
                memcpy(&out[k], b, 8);
            }
        }
        out += m;
        len -= m;
    }
    return GB_OK;
}

static int read_ascii(uff_reader *u, uff_set *s, size_t o, double *out, size_t len)
{
    /* the last index entry at or before o, or where the previous read stopped */
    size_t lo = 0, hi = s->n_marks;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (s->marks[mid].first <= o)
            lo = mid;
        else
            hi = mid;
    }
    uff_mark at = s->n_marks ? s->marks[lo] : (uff_mark){ s->data_off, 0 };
    if (s->cur.first <= o && s->cur.first >= at.first)
        at = s->cur;
    if (lines_seek(&u->L, at.off, u->path) != GB_OK)
        return GB_EIO;
    size_t idx = at.first;
    const size_t stop = o + len;
    while (idx < stop) {
        int r = lines_next(&u->L, u->path);
        if (r < 0)
            return GB_EIO;
        if (r == 0 || is_delim(u->L.buf, u->L.len))
            break;
        const size_t line_first = idx;
        const char *p = u->L.buf, *end = u->L.buf + u->L.len, *tok, *next;
        int k;
        while (idx < stop && (k = scan_real(p, end, &tok, &next)) != 0) {
            if (k < 0)
                return gb_error_set(GB_EDATA, "'%s': channel '%s': not a number at value %zu (the "
                                    "file changed since it was opened?)", u->path, s->name, idx);
            if (idx >= o && real_value(tok, next, &out[idx - o]) != GB_OK)
                return gb_error_set(GB_EDATA, "'%s': channel '%s': value %zu is too long",
                                    u->path, s->name, idx);
            idx++;
            p = next;
        }
        s->cur = (uff_mark){ u->L.start, line_first };
    }
    if (idx < stop)
        return gb_error_set(GB_EDATA, "'%s': channel '%s' ends at value %zu of %zu (the file "
                            "changed since it was opened?)", u->path, s->name, idx, s->n);
    return GB_OK;
}

static int uff_read(gb_io_reader *r, size_t i, size_t o, double *out, size_t len)
{
    uff_reader *u = (uff_reader *)r;
    uff_set *s = &u->sets[i];
    return s->binary ? read_binary(u, s, o, out, len) : read_ascii(u, s, o, out, len);
}

static int uff_meta(gb_io_reader *r, gb_recording *rec)
{
    uff_reader *u = (uff_reader *)r;
    for (size_t i = 0; i < u->base.n; i++) {
        const uff_set *s = &u->sets[i];
        size_t nl = strlen(s->name) + 16;
        char *key = malloc(nl);
        if (key == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        int rc;
        snprintf(key, nl, "%s.node", s->name);
        rc = gb_recording_set_meta_number(rec, key, (double)s->node);
        snprintf(key, nl, "%s.direction", s->name);
        if (rc == GB_OK)
            rc = gb_recording_set_meta_number(rec, key, (double)s->dir);
        snprintf(key, nl, "%s.start_s", s->name);
        if (rc == GB_OK && s->start_s != 0.0)
            rc = gb_recording_set_meta_number(rec, key, s->start_s);
        free(key);
        if (rc != GB_OK)
            return rc;
    }
    return GB_OK;
}

static const gb_io_reader_ops uff_ops = { .close = uff_close, .read = uff_read, .meta = uff_meta };

/* The checksum of the universal files we write (docs/io.md "UFF dataset 58 and 58b"): a
 * dataset 151 (header) first that says so, and a dataset 151 last whose record 2 holds the
 * CRC-32 of every byte before it. Both are fixed text, found without parsing. */
#define SUM_DIRECTIVE "    -1\n   151\ngearbench\ngearbench-checksum: crc32 of every byte before " \
                      "the last dataset (151)\ngearbench\nNONE\nNONE\ngearbench\nNONE\n    -1\n"
#define SUM_TRAILER_HEAD "    -1\n   151\ngearbench\ngearbench-crc32 "
#define SUM_TRAILER_TAIL " of every byte before this dataset\ngearbench\nNONE\nNONE\ngearbench\nNONE\n    -1\n"
enum { SUM_TRAILER = sizeof SUM_TRAILER_HEAD - 1 + 8 + sizeof SUM_TRAILER_TAIL - 1 };

static void sum_trailer(char out[SUM_TRAILER], uint32_t crc)
{
    memcpy(out, SUM_TRAILER_HEAD, sizeof SUM_TRAILER_HEAD - 1);
    gb_io_put_hex32(out + sizeof SUM_TRAILER_HEAD - 1, crc);
    memcpy(out + sizeof SUM_TRAILER_HEAD - 1 + 8, SUM_TRAILER_TAIL, sizeof SUM_TRAILER_TAIL - 1);
}

static int read_at(FILE *fp, void *buf, size_t n, off_t off)
{
    return fseeko(fp, off, SEEK_SET) == 0 && fread(buf, 1, n, fp) == n;
}

static int sum_check(FILE *fp, off_t size, const char *path)
{
    char t[SUM_TRAILER];
    const size_t hl = sizeof SUM_TRAILER_HEAD - 1, tl = sizeof SUM_TRAILER_TAIL - 1;
    int rc = GB_OK;
    if (size >= (off_t)SUM_TRAILER && read_at(fp, t, SUM_TRAILER, size - SUM_TRAILER) &&
        memcmp(t, SUM_TRAILER_HEAD, hl) == 0 && memcmp(t + hl + 8, SUM_TRAILER_TAIL, tl) == 0) {
        rc = gb_io_crc32_verify(fileno(fp), 0, size - SUM_TRAILER, t + hl, path, "last dataset (151)");
    } else {
        char d[sizeof SUM_DIRECTIVE - 1];
        if (size >= (off_t)sizeof d && read_at(fp, d, sizeof d, 0) && memcmp(d, SUM_DIRECTIVE, sizeof d) == 0)
            rc = gb_error_set(GB_EDATA, "'%s': its checksum dataset is missing (its first dataset says "
                              "one ends the file): the file is truncated or corrupt", path);
    }
    if (fseeko(fp, 0, SEEK_SET) != 0 && rc == GB_OK)
        rc = gb_error_set(GB_EIO, "cannot read '%s': %s", path, strerror(errno));
    return rc;
}

static gb_io_reader *open_uff58(const char *path, off_t size, const gb_read_options *opt)
{
    uff_scan S = { .path = path, .size = size };
    S.L.fp = fopen(path, "rb");
    if (S.L.fp == NULL) {
        gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    uff_reader *u = NULL;
    int rc = sum_check(S.L.fp, size, path);
    if (rc == GB_OK)
        rc = scan_file(&S);
    if (rc == GB_OK && S.n_sets == 0)
        rc = nothing_to_read(&S);
    if (rc == GB_OK)
        rc = unique_names(&S);
    if (rc == GB_OK) {
        const char **names = malloc((S.n_sets ? S.n_sets : 1) * sizeof *names);
        if (names == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t j = 0; rc == GB_OK && j < S.n_sets; j++)
            names[j] = S.sets[j].name;
        if (rc == GB_OK)
            rc = gb_io_selection_missing(opt, path, names, S.n_sets);
        free(names);
    }
    for (size_t j = 0; rc == GB_OK && j < S.n_sets; j++)
        if (gb_io_selected(opt, S.sets[j].name) && S.sets[j].problem != NULL)
            rc = gb_error_set(GB_EDATA, "'%s': dataset 58 #%zu ('%s') is a time response gearbench "
                              "cannot read: %s", path, S.sets[j].ordinal, S.sets[j].name,
                              S.sets[j].problem);
    if (rc == GB_OK) {
        u = calloc(1, sizeof *u);
        size_t n = 0;
        for (size_t j = 0; j < S.n_sets; j++)
            n += gb_io_selected(opt, S.sets[j].name) != 0;
        gb_channel *ch = calloc(n ? n : 1, sizeof *ch);
        uff_set *sets = calloc(n ? n : 1, sizeof *sets);
        char *p = strdup(path);
        if (u == NULL || ch == NULL || sets == NULL || p == NULL) {
            free(ch);
            free(sets);
            free(p);
            free(u);
            u = NULL;
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        } else {
            size_t k = 0;
            for (size_t j = 0; j < S.n_sets; j++) {
                if (!gb_io_selected(opt, S.sets[j].name)) {
                    set_free(&S.sets[j]);
                    continue;
                }
                sets[k] = S.sets[j];
                ch[k] = (gb_channel){ .name = sets[k].name, .unit = sets[k].unit,
                                      .sample_rate = sets[k].rate, .ppr = 0,
                                      .length = sets[k].n, .data = NULL };
                k++;
            }
            S.n_sets = 0;
            u->base = (gb_io_reader){ .ops = &uff_ops, .n = n, .ch = ch };
            u->path = p;
            u->sets = sets;
            u->fp = S.L.fp;
            u->L = (uff_lines){ .fp = S.L.fp };
            S.L.fp = NULL;
        }
    }
    for (size_t j = 0; j < S.n_sets; j++)
        set_free(&S.sets[j]);
    free(S.sets);
    free(S.L.buf);
    if (S.L.fp != NULL)
        fclose(S.L.fp);
    if (rc != GB_OK)
        return NULL;
    return &u->base;
}

/* Blank lines, then "-1", then a dataset number: the start of every universal file. */
static int probe_uff58(const gb_io_probe *p)
{
    const char *s = (const char *)p->head, *end = s + p->n;
    int stage = 0;
    while (s < end) {
        const char *e = memchr(s, '\n', (size_t)(end - s));
        if (e == NULL)
            return 0;   /* the line goes past what the probe sees */
        size_t n = (size_t)(e - s);
        while (n > 0 && s[n - 1] == '\r')
            n--;
        if (!is_blank(s, n)) {
            if (stage == 0) {
                if (!is_delim(s, n))
                    return 0;
                stage = 1;
            } else {
                long number;
                int binary;
                size_t rest;
                return dataset_number(s, n, &number, &binary, &rest) && number > 0;
            }
        }
        s = e + 1;
    }
    return 0;
}

/* ---- the writer ---- */

/* Record 9's specific data type and unit exponents (length, force, temperature) from a
 * unit string; general (1) when the unit says nothing the table knows. */
static void ordinate_kind(const char *unit, long *type, int *len_exp, int *force_exp, const char **label)
{
    static const struct { const char *unit; long type; int l, f; const char *label; } k[] = {
        { "m/s^2", 12, 1, 0, "Acceleration" }, { "m/s2", 12, 1, 0, "Acceleration" },
        { "m/s²", 12, 1, 0, "Acceleration" }, { "g", 12, 1, 0, "Acceleration" },
        { "m/s", 11, 1, 0, "Velocity" }, { "mm/s", 11, 1, 0, "Velocity" },
        { "m", 8, 1, 0, "Displacement" }, { "mm", 8, 1, 0, "Displacement" },
        { "um", 8, 1, 0, "Displacement" }, { "N", 13, 0, 1, "Force" },
        { "Pa", 15, -2, 1, "Pressure" }, { "rpm", 19, 0, 0, "Rpm" },
    };
    for (size_t i = 0; i < sizeof k / sizeof k[0]; i++)
        if (strcmp(unit, k[i].unit) == 0) {
            *type = k[i].type;
            *len_exp = k[i].l;
            *force_exp = k[i].f;
            *label = k[i].label;
            return;
        }
    *type = 1;
    *len_exp = *force_exp = 0;
    *label = "NONE";
}

static int text_fits(const char *s, size_t max)
{
    if (strlen(s) > max)
        return 0;
    for (const char *p = s; *p; p++)
        if (*p == '\n' || *p == '\r')
            return 0;
    return 1;
}

static long meta_long(const gb_recording *rec, const char *name, const char *suffix, long lo,
                      long hi, long dflt)
{
    size_t n = strlen(name) + strlen(suffix) + 1;
    char *key = malloc(n);
    double v;
    long out = dflt;
    if (key == NULL)
        return dflt;
    snprintf(key, n, "%s%s", name, suffix);
    if (gb_recording_get_meta_number(rec, key, &v) == GB_OK && v == floor(v) && v >= (double)lo &&
        v <= (double)hi)
        out = (long)v;
    free(key);
    return out;
}

static void put_double_le(unsigned char *b, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    for (int i = 0; i < 8; i++)
        b[i] = (unsigned char)(u >> (8 * i));
}

/* One value of the ASCII data: E20.12 as published for double precision; 11 digits after
 * the point for three-digit exponents so that a field always starts with a blank. out
 * holds 32 bytes; the field's length (20) is returned. */
static int ascii_value(char *out, double x)
{
    if (isnan(x))
        return snprintf(out, 32, "                 NaN");
    if (isinf(x))
        return snprintf(out, 32, "%20s", x < 0 ? "-Inf" : "Inf");
    if (x != 0.0 && (fabs(x) >= 1e100 || fabs(x) < 1e-99))
        return snprintf(out, 32, "%20.11E", x);
    return snprintf(out, 32, "%20.12E", x);
}

/* The streamed writer (gb_io_uff58_columns, column_writer.h): a dataset 58 (or 58b) per
 * channel, each channel's data records made as its samples come and kept in a scratch
 * file beside the output (the datasets follow one another, the samples come side by
 * side); finish writes the checksum's directive, each dataset's header (its node,
 * direction and start from the metadata) and data, and the checksum dataset. What it
 * holds: one block of text. */
typedef struct uff_out {
    char *path;
    const gb_channel *ch;
    size_t n;
    int binary;
    gb_io_spool *spool;
    size_t *done;          /* [n]: samples of each channel formatted */
} uff_out;

static void uff_out_free(uff_out *u)
{
    if (u == NULL)
        return;
    gb_io_spool_destroy(u->spool);
    free(u->done);
    free(u->path);
    free(u);
}

static int uff_cols_begin(void **ctx, const char *path, const gb_write_options *opt, const gb_channel *ch,
                          size_t n)
{
    const int binary = opt != NULL && opt->uff_binary;
    if (n == 0)
        return gb_error_set(GB_EINVAL, "cannot write '%s': a universal file needs at least one "
                            "channel", path);
    for (size_t i = 0; i < n; i++) {
        const gb_channel c = ch[i];
        if (!text_fits(c.name, UFF_ID_MAX) || is_none(c.name))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel name '%s' does not fit ID "
                                "line 1 of dataset 58 (80 characters, one line, not NONE)", path, c.name);
        if (!text_fits(c.unit, UFF_UNIT_MAX))
            return gb_error_set(GB_EINVAL, "cannot write '%s': the unit '%s' of channel '%s' does "
                                "not fit record 9's units label (20 characters)", path, c.unit, c.name);
        if (c.length > 9999999999.0 || (binary && c.length > (size_t)99999999999 / 8))
            return gb_error_set(GB_EINVAL, "cannot write '%s': channel '%s' has more samples than "
                                "record 7's count field holds", path, c.name);
    }
    /* refuse an output that cannot be created before the samples are made */
    gb_atomic_file *probe = gb_atomic_open(path);
    if (probe == NULL)
        return gb_error_code();
    gb_atomic_abort(probe);
    uff_out *u = calloc(1, sizeof *u);
    if (u == NULL || (u->path = strdup(path)) == NULL || (u->done = calloc(n, sizeof *u->done)) == NULL) {
        uff_out_free(u);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    u->ch = ch;
    u->n = n;
    u->binary = binary;
    if ((u->spool = gb_io_spool_create(path, n)) == NULL) {
        uff_out_free(u);
        return gb_error_code();
    }
    *ctx = u;
    return GB_OK;
}

static int uff_cols_append(void *ctx, size_t i, const double *x, size_t n)
{
    uff_out *u = ctx;
    enum { PER = 1024 };   /* values a pass */
    char text[PER * 21 + 32];
    unsigned char bin[PER * 8];
    int rc = GB_OK;
    for (size_t o = 0; rc == GB_OK && o < n; o += PER) {
        const size_t m = n - o < PER ? n - o : PER;
        if (u->binary) {
            for (size_t k = 0; k < m; k++)
                put_double_le(bin + 8 * k, x[o + k]);
            rc = gb_io_spool_write(u->spool, i, bin, 8 * m);
            continue;
        }
        size_t len = 0;
        for (size_t k = 0; k < m; k++) {
            const size_t at = u->done[i] + o + k;
            len += (size_t)ascii_value(text + len, x[o + k]);
            if (at % 4 == 3 || at + 1 == u->ch[i].length)
                text[len++] = '\n';
        }
        rc = gb_io_spool_write(u->spool, i, text, len);
    }
    u->done[i] += n;
    return rc;
}

static void uff_cols_abort(void *ctx)
{
    uff_out_free(ctx);
}

/* The trailer: the CRC-32 of what fp holds so far (read back from its start), appended. */
static int sum_append(FILE *fp, const char *path)
{
    uint32_t crc;
    /* the descriptor's offset: the datasets' samples were copied to it directly */
    off_t len = fflush(fp) == 0 ? lseek(fileno(fp), 0, SEEK_CUR) : -1;
    if (len < 0)
        return gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    int rc = gb_io_crc32_fd(fileno(fp), len, path, &crc);
    if (rc != GB_OK)
        return rc;
    char t[SUM_TRAILER];
    sum_trailer(t, crc);
    if (fwrite(t, 1, sizeof t, fp) != sizeof t || fflush(fp) != 0)
        return gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
    return GB_OK;
}

static int uff_cols_finish(void *ctx, const gb_recording *rec)
{
    uff_out *u = ctx;
    const char *path = u->path;
    gb_recording *none = rec == NULL ? gb_recording_create() : NULL;
    if (rec == NULL && none == NULL) {
        uff_out_free(u);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    if (rec == NULL)
        rec = none;
    gb_atomic_file *f = gb_atomic_open(path);
    int rc = f == NULL ? gb_error_code() : GB_OK;
    FILE *fp = f != NULL ? gb_atomic_stream(f) : NULL;
    if (fp != NULL)
        fputs(SUM_DIRECTIVE, fp);
    for (size_t i = 0; rc == GB_OK && i < u->n && !ferror(fp); i++) {
        const gb_channel c = u->ch[i];
        long type;
        int le, fe;
        const char *label;
        ordinate_kind(c.unit, &type, &le, &fe, &label);
        const long node = meta_long(rec, c.name, ".node", 0, 999999999, (long)i + 1);
        const long dir = meta_long(rec, c.name, ".direction", -6, 6, 0);
        double start = 0.0;
        {
            size_t kl = strlen(c.name) + 9;
            char *key = malloc(kl);
            if (key != NULL) {
                snprintf(key, kl, "%s.start_s", c.name);
                if (gb_recording_get_meta_number(rec, key, &start) != GB_OK || !isfinite(start))
                    start = 0.0;
                free(key);
            }
        }
        fputs("    -1\n", fp);
        if (u->binary)
            fprintf(fp, "%6d%c%6d%6d%12d%12zu%6d%6d%12d%12d\n", 58, 'b', 1, 2, 11, c.length * 8,
                    0, 0, 0, 0);
        else
            fprintf(fp, "%6d\n", 58);
        fprintf(fp, "%s\nNONE\nNONE\nNONE\nNONE\n", c.name);
        fprintf(fp, "%5d%10zu%5d%10d %-10s%10ld%4ld %-10s%10d%4d\n", 1, i + 1, 0, 0, "NONE", node,
                dir, "NONE", 0, 0);
        fprintf(fp, "%10d%10zu%10d%13.5E%13.6E%13.5E\n", 4, c.length, 1, start, 1.0 / c.sample_rate,
                0.0);
        fprintf(fp, "%10d%5d%5d%5d %-20s %-20s\n", 17, 0, 0, 0, "Time", "s");
        fprintf(fp, "%10ld%5d%5d%5d %-20s %-20s\n", type, le, fe, 0, label,
                c.unit[0] ? c.unit : "NONE");
        fprintf(fp, "%10d%5d%5d%5d %-20s %-20s\n", 0, 0, 0, 0, "NONE", "NONE");
        fprintf(fp, "%10d%5d%5d%5d %-20s %-20s\n", 0, 0, 0, 0, "NONE", "NONE");
        if (fflush(fp) != 0)
            rc = gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
        if (rc == GB_OK)
            rc = gb_io_spool_copy(u->spool, i, fileno(fp), NULL);
        fputs("    -1\n", fp);
    }
    if (rc == GB_OK)
        rc = ferror(fp) ? gb_error_set(GB_EIO, "cannot write '%s'", path) : sum_append(fp, path);
    gb_recording_destroy(none);
    uff_out_free(u);
    if (rc != GB_OK) {
        gb_atomic_abort(f);
        return rc;
    }
    return gb_atomic_commit(f);
}

const gb_io_column_format gb_io_uff58_columns = {
    .begin = uff_cols_begin,
    .append = uff_cols_append,
    .finish = uff_cols_finish,
    .abort = uff_cols_abort,
};

static int write_uff58(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    return gb_io_columns_write(&gb_io_uff58_columns, rec, path, opt);
}

static const char *const uff_extensions[] = { ".uff", ".unv", ".uf", NULL };

const gb_io_driver gb_io_driver_uff58 = {
    .name = "uff58",
    .format = GB_FORMAT_UFF58,
    .what = "UFF dataset 58/58b",
    .probe = probe_uff58,
    .open = open_uff58,
    .write = write_uff58,
    .extensions = uff_extensions,
};
