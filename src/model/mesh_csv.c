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

int gb_mesh_csv_next(gb_mesh_csv *r)
{
    for (;;) {
        errno = 0;
        ssize_t len = getline(&r->line, &r->cap, r->fp);
        if (len < 0) {
            if (ferror(r->fp))
                return gb_error_set(errno == ENOMEM ? GB_ENOMEM : GB_EIO,
                                    "cannot read '%s': %s", r->path, strerror(errno ? errno : EIO));
            return 0;
        }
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
