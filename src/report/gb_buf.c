/* gb_buf, the growable string the SVG and HTML writers build into, and the counted
 * allocator of the report code (gearbench/report.h): the k-th allocation can be made to
 * fail so that tests can walk every out-of-memory path. */
#include "report_internal.h"
#include "gearbench/error.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static _Thread_local long fail_at = -1;
static _Thread_local long alloc_count;

long gb_report_debug_fail_alloc(long k)
{
    long n = alloc_count;
    alloc_count = 0;
    fail_at = k < 0 ? -1 : k;
    return n;
}

static int should_fail(void)
{
    long i = alloc_count++;
    if (fail_at >= 0 && i == fail_at) {
        fail_at = -1;
        return 1;
    }
    return 0;
}

void *gbr_malloc(size_t n)
{
    void *p = should_fail() ? NULL : malloc(n ? n : 1);
    if (p == NULL)
        gb_error_set(GB_ENOMEM, "out of memory");
    return p;
}

void *gbr_calloc(size_t n, size_t size)
{
    void *p = should_fail() ? NULL : calloc(n ? n : 1, size ? size : 1);
    if (p == NULL)
        gb_error_set(GB_ENOMEM, "out of memory");
    return p;
}

void *gbr_realloc(void *p, size_t n)
{
    void *q = should_fail() ? NULL : realloc(p, n ? n : 1);
    if (q == NULL)
        gb_error_set(GB_ENOMEM, "out of memory");
    return q;
}

char *gbr_strdup(const char *s)
{
    if (s == NULL)
        return NULL;
    size_t n = strlen(s) + 1;
    char *p = gbr_malloc(n);
    if (p != NULL)
        memcpy(p, s, n);
    return p;
}

void gb_buf_init(gb_buf *b)
{
    b->data = NULL;
    b->len = 0;
    b->cap = 0;
    b->limit = 0;
    b->status = GB_OK;
}

void gb_buf_free(gb_buf *b)
{
    if (b == NULL)
        return;
    size_t limit = b->limit;
    free(b->data);
    gb_buf_init(b);
    b->limit = limit;
}

void gb_buf_reset(gb_buf *b)
{
    b->len = 0;
    if (b->data != NULL)
        b->data[0] = '\0';
    b->status = GB_OK;
}

/* Make room for `extra` more bytes plus the NUL. */
static int buf_reserve(gb_buf *b, size_t extra)
{
    if (b->status != GB_OK)
        return b->status;
    if (extra > SIZE_MAX - b->len - 1) {
        b->status = gb_error_set(GB_ENOMEM, "text buffer size overflow");
        return b->status;
    }
    size_t need = b->len + extra + 1;
    if (b->limit != 0 && need > b->limit) {
        b->status = gb_error_set(GB_ENOMEM, "text buffer exceeds its limit of %zu bytes", b->limit);
        return b->status;
    }
    if (need <= b->cap)
        return GB_OK;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < need)
        cap = cap > SIZE_MAX / 2 ? need : cap * 2;
    if (b->limit != 0 && cap > b->limit)
        cap = b->limit;
    char *p = gbr_realloc(b->data, cap);
    if (p == NULL) {
        b->status = GB_ENOMEM;
        return b->status;
    }
    if (b->data == NULL)
        p[0] = '\0';
    b->data = p;
    b->cap = cap;
    return GB_OK;
}

int gb_buf_append_n(gb_buf *b, const char *s, size_t n)
{
    int rc = buf_reserve(b, n);
    if (rc != GB_OK)
        return rc;
    if (n > 0)
        memcpy(b->data + b->len, s, n);
    b->len += n;
    b->data[b->len] = '\0';
    return GB_OK;
}

int gb_buf_append(gb_buf *b, const char *s)
{
    if (s == NULL)
        return b->status;
    return gb_buf_append_n(b, s, strlen(s));
}

int gb_buf_printf(gb_buf *b, const char *fmt, ...)
{
    if (b->status != GB_OK)
        return b->status;
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->status = gb_error_set(GB_EINVAL, "bad format string");
        return b->status;
    }
    if ((size_t)n < sizeof small)
        return gb_buf_append_n(b, small, (size_t)n);
    int rc = buf_reserve(b, (size_t)n);
    if (rc != GB_OK)
        return rc;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
    return GB_OK;
}

int gb_buf_append_html(gb_buf *b, const char *s)
{
    if (s == NULL)
        return b->status;
    const char *run = s;
    for (const char *p = s; ; p++) {
        unsigned char c = (unsigned char)*p;
        const char *rep = NULL;
        switch (c) {
        case '&': rep = "&amp;"; break;
        case '<': rep = "&lt;"; break;
        case '>': rep = "&gt;"; break;
        case '"': rep = "&quot;"; break;
        case '\'': rep = "&#39;"; break;
        default:
            /* XML 1.0 forbids most C0 controls, even as references. */
            if (c != '\0' && c < 0x20 && c != '\t' && c != '\n' && c != '\r')
                rep = "\xEF\xBF\xBD";
            else if (c == 0x7F)
                rep = "\xEF\xBF\xBD";
            break;
        }
        if (rep == NULL && c != '\0')
            continue;
        gb_buf_append_n(b, run, (size_t)(p - run));
        if (c == '\0')
            break;
        gb_buf_append(b, rep);
        run = p + 1;
    }
    return b->status;
}
