/* MATLAB timetables from a MAT v5 file's subsystem (see mat_subsystem.h): a small
 * bounds-checked reader of the MAT v5 elements the subsystem uses (numeric, char, cell,
 * struct and opaque arrays; compressed elements), then the timetables among the
 * FileWrapper__ cells. */
#include "mat_subsystem.h"
#include "gearbench/error.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

enum { MAX_DEPTH = 24 };

/* MAT v5 data types and array classes */
enum { MI_INT8 = 1, MI_UINT8, MI_INT16, MI_UINT16, MI_INT32, MI_UINT32, MI_SINGLE, MI_DOUBLE = 9,
       MI_INT64 = 12, MI_UINT64, MI_MATRIX, MI_COMPRESSED, MI_UTF8, MI_UTF16, MI_UTF32 };
enum { MX_CELL = 1, MX_STRUCT = 2, MX_CHAR = 4, MX_DOUBLE = 6, MX_UINT64 = 15, MX_OPAQUE = 17 };

typedef struct node {
    int cls;               /* mx class; 0: an empty element */
    size_t n;              /* elements (product of the dimensions) */
    double *num;           /* numeric: n values */
    char *str;             /* char: n characters (non-ASCII as '?') */
    struct node **kid;     /* cell: n; struct: n_fields per element; opaque: its content */
    size_t n_kid;
    char **fields;         /* struct: field names */
    size_t n_fields;
} node;

typedef struct ctx {
    int be;
    size_t inflated, max_inflated;
    size_t nodes;
} ctx;

static void node_free(node *x)
{
    if (x == NULL)
        return;
    for (size_t k = 0; k < x->n_kid; k++)
        node_free(x->kid[k]);
    free(x->kid);
    for (size_t k = 0; k < x->n_fields; k++)
        free(x->fields[k]);
    free(x->fields);
    free(x->num);
    free(x->str);
    free(x);
}

static uint32_t u32(const ctx *c, const unsigned char *p)
{
    return c->be ? (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]
                 : (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

static void load(const ctx *c, const unsigned char *p, unsigned char out[8], size_t size)
{
    for (size_t k = 0; k < size && k < 8; k++)
        out[k] = c->be ? p[size - 1 - k] : p[k];   /* to this machine's little-endian order */
}

static size_t type_size(uint32_t t)
{
    switch (t) {
    case MI_INT8: case MI_UINT8: case MI_UTF8: return 1;
    case MI_INT16: case MI_UINT16: case MI_UTF16: return 2;
    case MI_INT32: case MI_UINT32: case MI_SINGLE: case MI_UTF32: return 4;
    case MI_DOUBLE: case MI_INT64: case MI_UINT64: return 8;
    default: return 0;
    }
}

static double value_at(const ctx *c, uint32_t t, const unsigned char *p)
{
    unsigned char b[8] = { 0 };
    load(c, p, b, type_size(t));
    switch (t) {
    case MI_INT8: return (double)(int8_t)b[0];
    case MI_UINT8: case MI_UTF8: return (double)b[0];
    case MI_INT16: { int16_t v; memcpy(&v, b, 2); return v; }
    case MI_UINT16: case MI_UTF16: { uint16_t v; memcpy(&v, b, 2); return v; }
    case MI_INT32: { int32_t v; memcpy(&v, b, 4); return v; }
    case MI_UINT32: case MI_UTF32: { uint32_t v; memcpy(&v, b, 4); return v; }
    case MI_SINGLE: { float v; memcpy(&v, b, 4); return v; }
    case MI_DOUBLE: { double v; memcpy(&v, b, 8); return v; }
    case MI_INT64: { int64_t v; memcpy(&v, b, 8); return (double)v; }
    default: { uint64_t v; memcpy(&v, b, 8); return (double)v; }
    }
}

/* The element at buf[*pos] of len: its type, its data and byte count; *pos moves past
 * it (and its padding to 8 bytes). GB_EDATA when it does not fit. */
static int element(const ctx *c, const unsigned char *buf, size_t len, size_t *pos, uint32_t *type,
                   const unsigned char **data, size_t *nbytes)
{
    if (*pos > len || len - *pos < 8)
        return gb_error_set(GB_EDATA, "a subsystem element's tag runs past its data");
    uint32_t t = u32(c, buf + *pos);
    if (t >> 16) {   /* small element: the byte count in the high 16 bits, the type in the low */
        *type = t & 0xffff;
        *nbytes = t >> 16;
        if (*nbytes > 4)
            return gb_error_set(GB_EDATA, "a small subsystem element claims %zu bytes", *nbytes);
        *data = buf + *pos + 4;
        *pos += 8;
        return GB_OK;
    }
    *type = t;
    size_t nb = u32(c, buf + *pos + 4);
    if (nb > len - *pos - 8)
        return gb_error_set(GB_EDATA, "a subsystem element claims %zu bytes, %zu are left", nb, len - *pos - 8);
    *data = buf + *pos + 8;
    *nbytes = nb;
    size_t step = 8 + nb;
    if (t != MI_COMPRESSED)
        step += (8 - nb % 8) % 8;
    *pos = step > len - *pos ? len : *pos + step;
    return GB_OK;
}

static int matrix(ctx *c, const unsigned char *buf, size_t len, int depth, node **out);

/* A miMATRIX (or miCOMPRESSED holding one) element at buf[*pos]. */
static int next_matrix(ctx *c, const unsigned char *buf, size_t len, size_t *pos, int depth, node **out)
{
    uint32_t t = 0;
    const unsigned char *d = NULL;
    size_t nb = 0;
    int rc = element(c, buf, len, pos, &t, &d, &nb);
    if (rc != GB_OK)
        return rc;
    if (t == MI_MATRIX)
        return matrix(c, d, nb, depth, out);
    if (t != MI_COMPRESSED)
        return gb_error_set(GB_EDATA, "a subsystem element of type %u where an array was expected", (unsigned)t);
    /* inflate: the inner element's tag gives its size */
    unsigned char head[8];
    z_stream z = { 0 };
    if (inflateInit(&z) != Z_OK)
        return gb_error_set(GB_ENOMEM, "out of memory (zlib)");
    z.next_in = (unsigned char *)d;
    z.avail_in = (uInt)(nb > UINT32_MAX ? UINT32_MAX : nb);
    z.next_out = head;
    z.avail_out = 8;
    int zr = inflate(&z, Z_SYNC_FLUSH);
    if ((zr != Z_OK && zr != Z_STREAM_END) || z.avail_out != 0) {
        inflateEnd(&z);
        return gb_error_set(GB_EDATA, "a compressed subsystem element is corrupt");
    }
    size_t inner = 8 + (size_t)u32(c, head + 4);
    if (inner > c->max_inflated - c->inflated || inner / 1024 > nb + 1024) {
        inflateEnd(&z);
        return gb_error_set(GB_EDATA, "a compressed subsystem element claims %zu bytes", inner);
    }
    unsigned char *plain = malloc(inner);
    if (plain == NULL) {
        inflateEnd(&z);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    memcpy(plain, head, 8);
    z.next_out = plain + 8;
    z.avail_out = (uInt)(inner - 8);
    zr = inner > 8 ? inflate(&z, Z_FINISH) : Z_STREAM_END;
    inflateEnd(&z);
    if (zr != Z_STREAM_END || z.avail_out != 0) {
        free(plain);
        return gb_error_set(GB_EDATA, "a compressed subsystem element is corrupt or short");
    }
    c->inflated += inner;
    size_t p = 0;
    rc = next_matrix(c, plain, inner, &p, depth, out);
    free(plain);
    return rc;
}

static int matrix(ctx *c, const unsigned char *buf, size_t len, int depth, node **out)
{
    *out = NULL;
    if (depth > MAX_DEPTH || ++c->nodes > 10000000)
        return gb_error_set(GB_EDATA, "the subsystem nests too deep or holds too many arrays");
    node *x = calloc(1, sizeof *x);
    if (x == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    *out = x;
    if (len == 0)
        return GB_OK;   /* an empty array */
    size_t pos = 0, nb = 0;
    uint32_t t = 0;
    const unsigned char *d = NULL;
    int rc = element(c, buf, len, &pos, &t, &d, &nb);
    if (rc != GB_OK)
        return rc;
    if (t != MI_UINT32 || nb < 8)
        return gb_error_set(GB_EDATA, "a subsystem array without its flags");
    const uint32_t flags = u32(c, d);
    x->cls = (int)(flags & 0xff);
    if (x->cls == MX_OPAQUE) {
        for (int k = 0; k < 3 && rc == GB_OK; k++)   /* name, type system, class name */
            rc = element(c, buf, len, &pos, &t, &d, &nb);
        if (rc != GB_OK)
            return rc;
        if ((x->kid = calloc(1, sizeof *x->kid)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        x->n_kid = 1;
        return next_matrix(c, buf, len, &pos, depth + 1, &x->kid[0]);
    }
    if ((rc = element(c, buf, len, &pos, &t, &d, &nb)) != GB_OK)
        return rc;
    if (t != MI_INT32 || nb < 8 || nb % 4)
        return gb_error_set(GB_EDATA, "a subsystem array without its dimensions");
    size_t n = 1;
    for (size_t k = 0; k < nb / 4; k++) {
        uint32_t dim = u32(c, d + 4 * k);
        if (dim > INT32_MAX || (dim != 0 && n > SIZE_MAX / dim))
            return gb_error_set(GB_EDATA, "a subsystem array's dimensions overflow");
        n *= dim;
    }
    x->n = n;
    if ((rc = element(c, buf, len, &pos, &t, &d, &nb)) != GB_OK)   /* the name */
        return rc;
    if (x->cls == MX_CELL) {
        if (n > len / 8)
            return gb_error_set(GB_EDATA, "a subsystem cell claims %zu elements in %zu bytes", n, len);
        if (n > 0 && (x->kid = calloc(n, sizeof *x->kid)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t k = 0; k < n && rc == GB_OK; k++, x->n_kid++)
            rc = next_matrix(c, buf, len, &pos, depth + 1, &x->kid[k]);
        return rc;
    }
    if (x->cls == MX_STRUCT) {
        if ((rc = element(c, buf, len, &pos, &t, &d, &nb)) != GB_OK)
            return rc;
        if (t != MI_INT32 || nb != 4)
            return gb_error_set(GB_EDATA, "a subsystem struct without its field name length");
        const size_t fl = u32(c, d);
        if ((rc = element(c, buf, len, &pos, &t, &d, &nb)) != GB_OK)
            return rc;
        if (fl == 0 || fl > 4096 || nb % fl)
            return gb_error_set(GB_EDATA, "a subsystem struct's field names do not fit");
        const size_t nf = nb / fl;
        if ((nf > 0 && n > len / 8 / nf) || (nf > 0 && (x->fields = calloc(nf, sizeof *x->fields)) == NULL))
            return gb_error_set(nf > 0 && n > len / 8 / nf ? GB_EDATA : GB_ENOMEM,
                                "a subsystem struct claims more fields than its bytes hold");
        for (size_t k = 0; k < nf; k++, x->n_fields++) {
            if ((x->fields[k] = calloc(fl + 1, 1)) == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
            memcpy(x->fields[k], d + k * fl, fl);
        }
        const size_t nk = nf * n;
        if (nk > 0 && (x->kid = calloc(nk, sizeof *x->kid)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t k = 0; k < nk && rc == GB_OK; k++, x->n_kid++)
            rc = next_matrix(c, buf, len, &pos, depth + 1, &x->kid[k]);
        return rc;
    }
    const int numeric = x->cls >= MX_DOUBLE && x->cls <= MX_UINT64;
    if (!numeric && x->cls != MX_CHAR)
        return GB_OK;   /* sparse, function handles, ...: kept as an empty node */
    if (n == 0 && pos >= len)
        return GB_OK;   /* an empty array without its (empty) data element */
    if ((rc = element(c, buf, len, &pos, &t, &d, &nb)) != GB_OK)   /* the real part */
        return rc;
    const size_t es = type_size(t);
    if (es == 0 || nb / es < n)
        return gb_error_set(GB_EDATA, "a subsystem array of %zu elements has %zu bytes of type %u", n, nb,
                            (unsigned)t);
    if (x->cls == MX_CHAR) {
        if ((x->str = malloc(n + 1)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t k = 0; k < n; k++) {
            double v = value_at(c, t, d + k * es);
            x->str[k] = v >= 32 && v < 127 ? (char)v : '?';
        }
        x->str[n] = '\0';
        return GB_OK;
    }
    if (n > 0 && (x->num = malloc(n * sizeof *x->num)) == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory for a subsystem array of %zu elements", n);
    for (size_t k = 0; k < n; k++)
        x->num[k] = value_at(c, t, d + k * es);
    return GB_OK;
}

static node *field(const node *s, size_t elem, const char *name)
{
    if (s == NULL || s->cls != MX_STRUCT || elem >= s->n)
        return NULL;
    for (size_t k = 0; k < s->n_fields; k++)
        if (strcmp(s->fields[k], name) == 0 && elem * s->n_fields + k < s->n_kid)
            return s->kid[elem * s->n_fields + k];
    return NULL;
}

static char *str_dup(const char *s)
{
    char *d = malloc(strlen(s) + 1);
    if (d != NULL)
        strcpy(d, s);
    return d;
}

static int cmp_double(const void *pa, const void *pb)
{
    const double a = *(const double *)pa, b = *(const double *)pb;
    return (a > b) - (a < b);
}

/* the uniform step (s) of row times in ms, or 0 */
static double uniform_step(const double *ms, size_t n)
{
    if (n < 2)
        return 0.0;
    double *d = malloc((n - 1) * sizeof *d);
    if (d == NULL)
        return 0.0;
    for (size_t k = 0; k + 1 < n; k++)
        d[k] = ms[k + 1] - ms[k];
    qsort(d, n - 1, sizeof *d, cmp_double);
    const double med = d[(n - 1) / 2];
    int ok = med > 0.0 && isfinite(med);
    for (size_t k = 0; ok && k + 1 < n; k++)
        ok = fabs(ms[k + 1] - ms[k] - med) <= 0.01 * med;
    free(d);
    return ok ? med / 1000.0 : 0.0;
}

/* The table of struct `s` (cells[k]), or 0 when it is not a timetable's properties. */
static int take_table(node *const *cells, size_t k, gb_mat_table *tb)
{
    const node *s = cells[k];
    const node *vn = field(s, 0, "varNames"), *dt = field(s, 0, "data"), *vu = field(s, 0, "varUnits");
    if (s->n != 1 || field(s, 0, "rowTimes") == NULL || vn == NULL || dt == NULL || vn->cls != MX_CELL ||
        dt->cls != MX_CELL || vn->n_kid == 0 || vn->n_kid != dt->n_kid)
        return 0;
    const size_t nv = vn->n_kid, rows = dt->kid[0]->n;
    for (size_t v = 0; v < nv; v++) {
        const node *a = dt->kid[v], *nm = vn->kid[v];
        if (a->num == NULL || a->n != rows || nm->str == NULL || nm->str[0] == '\0')
            return 0;
    }
    *tb = (gb_mat_table){ .n_vars = nv, .rows = rows };
    tb->names = calloc(nv, sizeof *tb->names);
    tb->units = calloc(nv, sizeof *tb->units);
    tb->data = calloc(nv, sizeof *tb->data);
    if (tb->names == NULL || tb->units == NULL || tb->data == NULL)
        return -1;
    for (size_t v = 0; v < nv; v++) {
        node *a = dt->kid[v];
        const char *u = vu != NULL && vu->cls == MX_CELL && v < vu->n_kid && vu->kid[v]->str != NULL
                            ? vu->kid[v]->str : "";
        if ((tb->names[v] = str_dup(vn->kid[v]->str)) == NULL || (tb->units[v] = str_dup(u)) == NULL)
            return -1;
        tb->data[v] = a->num;   /* taken over */
        a->num = NULL;
    }
    for (size_t j = k; j-- > 0;)
        if (cells[j]->cls == MX_DOUBLE && cells[j]->n == rows && cells[j]->num != NULL) {
            tb->step_s = uniform_step(cells[j]->num, rows);
            break;
        }
    return 1;
}

static void table_clear(gb_mat_table *t)
{
    for (size_t v = 0; v < t->n_vars; v++) {
        if (t->names)
            free(t->names[v]);
        if (t->units)
            free(t->units[v]);
        if (t->data)
            free(t->data[v]);
    }
    free(t->names);
    free(t->units);
    free(t->data);
    *t = (gb_mat_table){ 0 };
}

void gb_mat_tables_free(gb_mat_table *tables, size_t count)
{
    for (size_t i = 0; tables != NULL && i < count; i++)
        table_clear(&tables[i]);
    free(tables);
}

int gb_mat_timetables(const unsigned char *ws, size_t n, size_t max_inflated, gb_mat_table **tables,
                      size_t *count)
{
    *tables = NULL;
    *count = 0;
    if (n < 16 || !((ws[2] == 'I' && ws[3] == 'M') || (ws[2] == 'M' && ws[3] == 'I')))
        return gb_error_set(GB_EDATA, "the MATLAB subsystem does not start with a MAT v5 header");
    ctx c = { .be = ws[2] == 'M', .max_inflated = max_inflated };
    size_t pos = 8;
    node *top = NULL;
    int rc = next_matrix(&c, ws, n, &pos, 0, &top);
    const node *mcos = rc == GB_OK ? field(top, 0, "MCOS") : NULL;
    const node *arr = mcos != NULL && mcos->cls == MX_OPAQUE && mcos->n_kid == 1 ? mcos->kid[0] : NULL;
    if (rc == GB_OK && arr != NULL && arr->cls == MX_CELL) {
        for (size_t k = 0; rc == GB_OK && k < arr->n_kid; k++) {
            if (arr->kid[k]->cls != MX_STRUCT)
                continue;
            gb_mat_table tb = { 0 };
            int got = take_table(arr->kid, k, &tb);
            if (got < 0) {
                table_clear(&tb);
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            if (got == 0)
                continue;
            gb_mat_table *g = realloc(*tables, (*count + 1) * sizeof *g);
            if (g == NULL) {
                table_clear(&tb);
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            *tables = g;
            g[(*count)++] = tb;
        }
    }
    node_free(top);
    if (rc != GB_OK) {
        gb_mat_tables_free(*tables, *count);
        *tables = NULL;
        *count = 0;
    }
    return rc;
}
