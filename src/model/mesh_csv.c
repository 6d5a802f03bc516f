/* The strict CSV reader behind the mesh surface and FE files (private to src/model):
 * one message per problem, naming the file, the line and the field. */
#include "model/mesh_csv.h"

#include "gearbench/error.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int gb_mesh_csv_open(gb_mesh_csv *r, const char *path)
{
    memset(r, 0, sizeof *r);
    r->path = path;
    if (path == NULL)
        return gb_error_set(GB_EINVAL, "no input path");
    r->fp = fopen(path, "rb");
    if (r->fp == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(r->fp), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(r->fp);
        r->fp = NULL;
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': Is a directory", path);
    }
    return GB_OK;
}

void gb_mesh_csv_close(gb_mesh_csv *r)
{
    if (r->fp != NULL)
        fclose(r->fp);
    free(r->line);
    r->fp = NULL;
    r->line = NULL;
    r->cap = 0;
}

/* One line into r->line, at most GB_MESH_CSV_LINE_MAX bytes before its '\n': the
 * length, -1 at end of file, -2 for a read error, -3 for a longer line. The buffer
 * never grows past the limit, whatever the input (/dev/zero, a 1 GB line). */
static ssize_t read_line(gb_mesh_csv *r)
{
    if (r->line == NULL) {
        r->cap = GB_MESH_CSV_LINE_MAX + 1;
        r->line = malloc(r->cap);
        if (r->line == NULL)
            return -4;
    }
    size_t len = 0;
    int c;
    while ((c = getc_unlocked(r->fp)) != EOF) {
        if (len == GB_MESH_CSV_LINE_MAX)
            return -3;
        r->line[len++] = (char)c;
        if (c == '\n')
            break;
    }
    r->line[len] = '\0';
    if (c == EOF && ferror(r->fp))
        return -2;
    return len == 0 && c == EOF ? -1 : (ssize_t)len;
}

int gb_mesh_csv_next(gb_mesh_csv *r)
{
    for (;;) {
        errno = 0;
        ssize_t len = read_line(r);
        if (len == -4)
            return gb_error_set(GB_ENOMEM, "out of memory reading '%s'", r->path);
        if (len == -3)
            return gb_error_set(GB_EDATA, "'%s' line %zu: longer than %d bytes (not a mesh "
                                "stiffness file?)", r->path, r->lineno + 1, GB_MESH_CSV_LINE_MAX);
        if (len == -2)
            return gb_error_set(GB_EIO, "cannot read '%s': %s", r->path, strerror(errno ? errno : EIO));
        if (len < 0)
            return 0;
        r->lineno++;
        if (memchr(r->line, '\0', (size_t)len) != NULL)
            return gb_error_set(GB_EDATA, "'%s' line %zu: not a text file (NUL byte)",
                                r->path, r->lineno);
        while (len > 0 && (r->line[len - 1] == '\n' || r->line[len - 1] == '\r' ||
                           r->line[len - 1] == ' ' || r->line[len - 1] == '\t'))
            r->line[--len] = '\0';
        const char *s = r->line;
        if (r->lineno == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
            (unsigned char)s[2] == 0xBF)
            memmove(r->line, r->line + 3, (size_t)len - 2);
        s = r->line;
        while (*s == ' ' || *s == '\t')
            s++;
        if (*s == '\0' || *s == '#')
            continue;
        return 1;
    }
}

int gb_mesh_csv_header(const gb_mesh_csv *r, const char *const *names, size_t n)
{
    const char *s = r->line;
    for (size_t i = 0; i < n; i++) {
        while (*s == ' ' || *s == '\t')
            s++;
        size_t len = strlen(names[i]);
        if (strncmp(s, names[i], len) != 0)
            goto bad;
        s += len;
        while (*s == ' ' || *s == '\t')
            s++;
        if (i + 1 < n) {
            if (*s != ',')
                goto bad;
            s++;
        }
    }
    if (*s == '\0')
        return GB_OK;
bad:;
    char expected[512];
    size_t off = 0;
    for (size_t i = 0; i < n && off < sizeof expected; i++)
        off += (size_t)snprintf(expected + off, sizeof expected - off, "%s%s", i ? "," : "", names[i]);
    return gb_error_set(GB_EDATA, "'%s' line %zu: wrong header '%.80s' (expected '%s')",
                        r->path, r->lineno, r->line, expected);
}

int gb_mesh_csv_numbers(const gb_mesh_csv *r, const char *const *names, double *out, size_t n)
{
    const char *s = r->line;
    for (size_t i = 0; i < n; i++) {
        char *end;
        errno = 0;
        double v = strtod(s, &end);
        const char *e = end;
        while (*e == ' ' || *e == '\t')
            e++;
        if (end == s || (*e != ',' && *e != '\0')) {
            const char *f = s;
            while (*f == ' ' || *f == '\t')
                f++;
            size_t flen = strcspn(f, ",");
            if (*f == '\0' || flen == 0)
                return gb_error_set(GB_EDATA, "'%s' line %zu: missing value for '%s' (expected %zu fields)",
                                    r->path, r->lineno, names[i], n);
            return gb_error_set(GB_EDATA, "'%s' line %zu: '%.*s' is not a number (%s)", r->path,
                                r->lineno, (int)(flen > 40 ? 40 : flen), f, names[i]);
        }
        if (!isfinite(v) || (errno == ERANGE && fabs(v) > 1.0))
            return gb_error_set(GB_EDATA, "'%s' line %zu: %s is not finite", r->path, r->lineno,
                                names[i]);
        out[i] = v;
        if (i + 1 < n) {
            if (*e != ',')
                return gb_error_set(GB_EDATA, "'%s' line %zu: missing value for '%s' (expected %zu fields)",
                                    r->path, r->lineno, names[i + 1], n);
            s = e + 1;
        } else if (*e != '\0') {
            return gb_error_set(GB_EDATA, "'%s' line %zu: more than %zu fields", r->path,
                                r->lineno, n);
        }
    }
    return GB_OK;
}

/* Position i of the folded sequence: p = 1 is p = 0 one pitch later. */
static double folded_at(const double *pos, int shift, size_t i)
{
    return shift ? (i == 0 ? 0.0 : pos[i - 1]) : pos[i];
}

int gb_mesh_check_pitch_cover(const char *path, const double *pos, size_t n)
{
    /* fold p = 1 onto p = 0: dropped when p = 0 is there, else it becomes p = 0 */
    size_t m = n;
    int shift = 0, folded = n > 0 && pos[n - 1] == 1.0;
    if (folded) {
        if (pos[0] == 0.0)
            m = n - 1;
        else
            shift = 1;
    }
    if (m < 2)
        return gb_error_set(GB_EDATA, "'%s': %zu pitch position%s (p = %.6g%s): at least 2 are "
                            "needed to describe the mesh over a pitch (a file cut after its first "
                            "position?)", path, m, m == 1 ? "" : "s", n > 0 ? pos[0] : 0.0,
                            folded ? "; p = 1 is p = 0" : "");
    double gap_max = 0.0, gap_min = 1.0;
    size_t at_min = 0;
    for (size_t i = 0; i + 1 < m; i++) {
        double g = folded_at(pos, shift, i + 1) - folded_at(pos, shift, i);
        if (g > gap_max)
            gap_max = g;
        if (g < gap_min) {
            gap_min = g;
            at_min = i;
        }
    }
    double first = folded_at(pos, shift, 0), last = folded_at(pos, shift, m - 1);
    if (gap_min < 1e-6)
        return gb_error_set(GB_EDATA, "'%s': pitch positions %.17g and %.17g are %.3g of a pitch "
                            "apart (less than 1e-6: one position written twice with different "
                            "rounding?)", path, folded_at(pos, shift, at_min),
                            folded_at(pos, shift, at_min + 1), gap_min);
    double wrap = first + 1.0 - last;
    if (wrap > 1.5 * gap_max * (1.0 + 1e-9))
        return gb_error_set(GB_EDATA, "'%s': the pitch positions stop at p = %.6g: the gap to the "
                            "next pitch (p = %.6g + 1) is %.3g of the pitch, %.1f times the largest "
                            "gap between positions (%.3g); the grid does not cover a pitch (a file "
                            "cut short?)", path, last, first, wrap, wrap / gap_max, gap_max);
    return GB_OK;
}
