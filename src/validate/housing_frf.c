/* A measured housing FRF (docs/validate.md, "The housing path: [housing]"): the
 * accelerance (m/s^2)/N from a bearing force to the bench's accelerometer, as an
 * impact-hammer tap test gives it, read from CSV (frequency_Hz and real/imag or
 * magnitude/phase columns) and interpolated linearly in real and imaginary part between
 * its frequency lines. The validation multiplies the model's order k by H(k f_w) before
 * any comparison: a linear filter acts order by order on a periodic signal, so this is
 * exact for a TSA. */
#include "gearbench/validate.h"
#include "gearbench/error.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

struct gb_housing_frf {
    size_t n;
    double *f, *re, *im;   /* [n], f strictly increasing */
};

void gb_housing_frf_destroy(gb_housing_frf *h)
{
    if (h == NULL)
        return;
    free(h->f);
    free(h->re);
    free(h->im);
    free(h);
}

/* the column layout the header names */
enum { COL_REIM, COL_MAGDEG, COL_MAGRAD };

/* trimmed copy of field [s, e) into out (lower case) */
static void field_copy(const char *s, const char *e, char *out, size_t cap)
{
    while (s < e && isspace((unsigned char)*s))
        s++;
    while (e > s && isspace((unsigned char)e[-1]))
        e--;
    size_t n = (size_t)(e - s);
    if (n >= cap)
        n = cap - 1;
    for (size_t i = 0; i < n; i++)
        out[i] = (char)tolower((unsigned char)s[i]);
    out[n] = '\0';
}

/* split a line at commas into at most 4 fields; the count */
static int split(const char *line, char fields[4][64])
{
    int n = 0;
    const char *s = line;
    for (;;) {
        const char *e = strchr(s, ',');
        const char *end = e ? e : s + strlen(s);
        if (n < 4)
            field_copy(s, end, fields[n], sizeof fields[n]);
        n++;
        if (e == NULL)
            break;
        s = e + 1;
    }
    return n;
}

static int is_one_of(const char *f, const char *const *names)
{
    for (; *names != NULL; names++)
        if (strcmp(f, *names) == 0)
            return 1;
    return 0;
}

static int parse_header(const char *name, int line, char fields[4][64], int nf, int *layout)
{
    static const char *const freq[] = {"frequency_hz", "frequency", "freq_hz", "f_hz", NULL};
    static const char *const re[] = {"real", "re", NULL}, *const im[] = {"imag", "im", "imaginary", NULL};
    static const char *const mag[] = {"magnitude", "mag", "abs", NULL};
    if (nf != 3 || !is_one_of(fields[0], freq))
        return gb_error_set(GB_ECONFIG, "%s:%d: expected the header 'frequency_Hz,real,imag' or "
                            "'frequency_Hz,magnitude,phase_deg' (or phase_rad), got %d column(s) "
                            "starting '%s'", name, line, nf, fields[0]);
    if (is_one_of(fields[1], re) && is_one_of(fields[2], im)) {
        *layout = COL_REIM;
        return GB_OK;
    }
    if (is_one_of(fields[1], mag) && strcmp(fields[2], "phase_deg") == 0) {
        *layout = COL_MAGDEG;
        return GB_OK;
    }
    if (is_one_of(fields[1], mag) && strcmp(fields[2], "phase_rad") == 0) {
        *layout = COL_MAGRAD;
        return GB_OK;
    }
    if (is_one_of(fields[1], mag) && strcmp(fields[2], "phase") == 0)
        return gb_error_set(GB_ECONFIG, "%s:%d: column 'phase' does not say its unit: name it "
                            "phase_deg or phase_rad", name, line);
    return gb_error_set(GB_ECONFIG, "%s:%d: columns '%s,%s' are neither real,imag nor "
                        "magnitude,phase_deg|phase_rad", name, line, fields[1], fields[2]);
}

static int parse_value(const char *s, double *out)
{
    if (s[0] == '\0')
        return 0;
    char *end;
    errno = 0;
    double d = strtod(s, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(d))
        return 0;
    *out = d;
    return 1;
}

static int push(gb_housing_frf *h, size_t *cap, double f, double re, double im)
{
    if (h->n == *cap) {
        size_t nc = *cap ? 2 * *cap : 256;
        double *a = realloc(h->f, nc * sizeof *a);
        if (a == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        h->f = a;
        double *b = realloc(h->re, nc * sizeof *b);
        if (b == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        h->re = b;
        double *c = realloc(h->im, nc * sizeof *c);
        if (c == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        h->im = c;
        *cap = nc;
    }
    h->f[h->n] = f;
    h->re[h->n] = re;
    h->im[h->n] = im;
    h->n++;
    return GB_OK;
}

gb_housing_frf *gb_housing_frf_parse(const char *text, size_t size, const char *name)
{
    if (text == NULL && size > 0) {
        gb_error_set(GB_EINVAL, "housing FRF: NULL text");
        return NULL;
    }
    if (name == NULL)
        name = "(FRF)";
    gb_housing_frf *h = calloc(1, sizeof *h);
    if (h == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    size_t cap = 0, pos = 0;
    int line = 0, layout = -1, rc = GB_OK;
    char buf[1024];
    while (pos < size && rc == GB_OK) {
        size_t e = pos;
        while (e < size && text[e] != '\n')
            e++;
        line++;
        size_t len = e - pos;
        if (memchr(text + pos, '\0', len) != NULL) {
            rc = gb_error_set(GB_ECONFIG, "%s:%d: not a text file (NUL byte)", name, line);
            break;
        }
        if (len >= sizeof buf) {
            rc = gb_error_set(GB_ECONFIG, "%s:%d: line longer than %zu characters", name, line,
                              sizeof buf - 1);
            break;
        }
        memcpy(buf, text + pos, len);
        buf[len] = '\0';
        pos = e + 1;
        if (len > 0 && buf[len - 1] == '\r')
            buf[--len] = '\0';
        const char *s = buf;
        if (line == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
            (unsigned char)s[2] == 0xBF)
            s += 3;
        while (isspace((unsigned char)*s))
            s++;
        if (*s == '\0' || *s == '#')
            continue;
        char fields[4][64];
        int nf = split(s, fields);
        if (layout < 0) {
            rc = parse_header(name, line, fields, nf, &layout);
            continue;
        }
        double v[3];
        if (nf != 3) {
            rc = gb_error_set(GB_ECONFIG, "%s:%d: %d field(s), expected 3 (frequency and two values)",
                              name, line, nf);
            break;
        }
        for (int k = 0; k < 3 && rc == GB_OK; k++)
            if (!parse_value(fields[k], &v[k]))
                rc = gb_error_set(GB_ECONFIG, "%s:%d: field %d '%s' is not a finite number", name,
                                  line, k + 1, fields[k]);
        if (rc != GB_OK)
            break;
        if (v[0] < 0.0) {
            rc = gb_error_set(GB_ECONFIG, "%s:%d: frequency %g Hz is negative", name, line, v[0]);
            break;
        }
        if (h->n > 0 && !(v[0] > h->f[h->n - 1])) {
            rc = gb_error_set(GB_ECONFIG, "%s:%d: frequency %.9g Hz is not above the previous line's "
                              "%.9g Hz: the lines must be in increasing frequency", name, line, v[0],
                              h->f[h->n - 1]);
            break;
        }
        double re = v[1], im = v[2];
        if (layout != COL_REIM) {
            if (v[1] < 0.0) {
                rc = gb_error_set(GB_ECONFIG, "%s:%d: magnitude %g is negative", name, line, v[1]);
                break;
            }
            double ph = layout == COL_MAGDEG ? v[2] * (M_PI / 180.0) : v[2];
            re = v[1] * cos(ph);
            im = v[1] * sin(ph);
        }
        rc = push(h, &cap, v[0], re, im);
    }
    if (rc == GB_OK && layout < 0)
        rc = gb_error_set(GB_ECONFIG, "%s:%d: no header 'frequency_Hz,real,imag' (an empty FRF)",
                          name, line > 0 ? line : 1);
    if (rc == GB_OK && h->n < 2)
        rc = gb_error_set(GB_ECONFIG, "%s:%d: %zu frequency line(s): an FRF needs at least 2", name,
                          line, h->n);
    if (rc != GB_OK) {
        gb_housing_frf_destroy(h);
        return NULL;
    }
    return h;
}

gb_housing_frf *gb_housing_frf_load(const char *path)
{
    if (path == NULL) {
        gb_error_set(GB_EINVAL, "housing FRF: NULL path");
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
        return NULL;
    }
    char *text = NULL;
    size_t n = 0, cap = 0;
    int err = 0;
    for (;;) {
        if (n + 65536 > cap) {
            /* a tap test's FRF has thousands of lines: 256 MB is far beyond any */
            if (cap >= ((size_t)256 << 20)) {
                err = 2;
                break;
            }
            size_t nc = cap ? 2 * cap : 65536 * 2;
            char *t = realloc(text, nc);
            if (t == NULL) {
                err = 1;
                break;
            }
            text = t;
            cap = nc;
        }
        size_t got = fread(text + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    if (!err && ferror(f))
        err = 3;
    fclose(f);
    gb_housing_frf *h = NULL;
    if (err == 1)
        gb_error_set(GB_ENOMEM, "out of memory reading '%s'", path);
    else if (err == 2)
        gb_error_set(GB_ECONFIG, "%s: larger than 256 MB: not an FRF", path);
    else if (err == 3)
        gb_error_set(GB_ENOINPUT, "cannot read '%s': %s", path, strerror(errno));
    else
        h = gb_housing_frf_parse(text, n, path);
    free(text);
    return h;
}

size_t gb_housing_frf_lines(const gb_housing_frf *h, double *f_lo, double *f_hi)
{
    if (h == NULL)
        return 0;
    if (f_lo != NULL)
        *f_lo = h->f[0];
    if (f_hi != NULL)
        *f_hi = h->f[h->n - 1];
    return h->n;
}

int gb_housing_frf_eval(const gb_housing_frf *h, double f, double *re, double *im)
{
    if (h == NULL || re == NULL || im == NULL)
        return gb_error_set(GB_EINVAL, "housing FRF: NULL argument");
    if (!(f >= h->f[0] && f <= h->f[h->n - 1]))
        return gb_error_set(GB_EINVAL, "housing FRF: %.9g Hz is outside its lines %.9g .. %.9g Hz", f,
                            h->f[0], h->f[h->n - 1]);
    /* the last line at or below f */
    size_t lo = 0, hi = h->n - 1;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (h->f[mid] <= f)
            lo = mid;
        else
            hi = mid;
    }
    if (f == h->f[lo] || lo == h->n - 1) {
        *re = h->re[lo];
        *im = h->im[lo];
        return GB_OK;
    }
    if (f == h->f[hi]) {
        *re = h->re[hi];
        *im = h->im[hi];
        return GB_OK;
    }
    double u = (f - h->f[lo]) / (h->f[hi] - h->f[lo]);
    /* this form never overflows for finite lines */
    *re = (1.0 - u) * h->re[lo] + u * h->re[hi];
    *im = (1.0 - u) * h->im[lo] + u * h->im[hi];
    return GB_OK;
}
