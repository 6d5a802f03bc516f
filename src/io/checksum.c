/* src/io/checksum.c — CRC-32 of buffers and of files read in pieces (checksum.h). */
#include "checksum.h"
#include "isolate.h"
#include "gearbench/error.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <libdeflate.h>

uint32_t gb_io_crc32(uint32_t crc, const void *p, size_t n)
{
    return n == 0 ? crc : libdeflate_crc32(crc, p, n);
}

int gb_io_crc32_fd(int fd, off_t len, const char *path, uint32_t *crc)
{
    return gb_io_crc32_range(fd, 0, len, path, crc);
}

int gb_io_crc32_range(int fd, off_t from, off_t len, const char *path, uint32_t *crc)
{
    enum { PIECE = 1 << 20 };
    unsigned char *buf = malloc(PIECE);
    if (buf == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    uint32_t c = 0;
    int rc = GB_OK;
    for (off_t at = from; at < len;) {
        size_t want = len - at < PIECE ? (size_t)(len - at) : (size_t)PIECE;
        ssize_t got = pread(fd, buf, want, at);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            rc = gb_error_set(GB_EIO, "cannot read '%s': %s", path, strerror(errno));
            break;
        }
        if (got == 0) {
            rc = gb_error_set(GB_EDATA, "'%s' is truncated: %lld bytes, its checksum covers %lld",
                              path, (long long)at, (long long)len);
            break;
        }
        c = libdeflate_crc32(c, buf, (size_t)got);
        at += got;
    }
    free(buf);
    *crc = c;
    return rc;
}

int gb_io_hex32(const unsigned char *s, uint32_t *v)
{
    uint32_t x = 0;
    for (int i = 0; i < 8; i++) {
        unsigned c = s[i];
        unsigned d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : 16;
        if (d == 16)
            return 0;
        x = x << 4 | d;
    }
    *v = x;
    return 1;
}

void gb_io_put_hex32(char *out, uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    for (int i = 7; i >= 0; i--, v >>= 4)
        out[i] = digits[v & 15];
}

int gb_io_crc32_verify(int fd, off_t from, off_t to, const char *digits, const char *path,
                       const char *where)
{
    uint32_t want;
    if (!gb_io_hex32((const unsigned char *)digits, &want))
        return gb_error_set(GB_EDATA, "'%s': its checksum (%s) is not 8 hex digits: the file is "
                            "corrupt", path, where);
    return gb_io_crc32_verify_value(fd, from, to, want, path, where);
}

int gb_io_crc32_verify_value(int fd, off_t from, off_t to, uint32_t want, const char *path,
                             const char *where)
{
    uint32_t got;
    int rc = gb_io_crc32_range(fd, from, to, path, &got);
    if (rc != GB_OK)
        return rc;
    if (got != want)
        return gb_error_set(GB_EDATA, "'%s': checksum mismatch: the file is corrupt (its %s says "
                            "crc32 %08x, its bytes give %08x; copy it again from its source)",
                            path, where, (unsigned)want, (unsigned)got);
    return GB_OK;
}

int gb_io_mat_sum_header(char header[116], uint32_t crc)
{
    const size_t p = sizeof GB_IO_MAT_SUM_PREFIX - 1, t = sizeof GB_IO_MAT_SUM_TAIL - 1;
    _Static_assert(sizeof GB_IO_MAT_SUM_PREFIX - 1 + 8 + sizeof GB_IO_MAT_SUM_TAIL - 1 <= 116,
                   "the MAT header text holds 116 bytes");
    memset(header, ' ', 116);
    memcpy(header, GB_IO_MAT_SUM_PREFIX, p);
    gb_io_put_hex32(header + p, crc);
    memcpy(header + p + 8, GB_IO_MAT_SUM_TAIL, t);
    return GB_OK;
}

int gb_io_mat_sum_check(const char *path, off_t size, const unsigned char *head, size_t n)
{
    const size_t p = sizeof GB_IO_MAT_SUM_PREFIX - 1;
    if (n < 128 || size < 128 || memcmp(head, GB_IO_MAT_SUM_PREFIX, p) != 0)
        return GB_OK;   /* not ours, or written before the checksum: read as it is */
    /* In the isolated child, a large file is left to the process (a bounded read, nothing
     * to isolate, whose time could pass the child's limit); a small one is verified first,
     * so that a damaged file is named by its checksum, not by what the walk met. */
    if (gb_io_isolated_child() && size > ((off_t)256 << 20))
        return GB_OK;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    int rc = gb_io_crc32_verify(fd, 116, size, (const char *)head + p, path, "header");
    close(fd);
    return rc;
}

/* ---- MAT v4 ---- */

static void put_u32le(unsigned char *p, uint32_t v)
{
    for (int b = 0; b < 4; b++)
        p[b] = (unsigned char)(v >> (8 * b));
}

/* a v4 matrix header (MathWorks "MAT-File Format", level 4), little-endian, and its name */
static size_t mat4_head(unsigned char *out, uint32_t type, uint32_t rows, uint32_t cols, const char *name)
{
    const size_t l = strlen(name) + 1;
    put_u32le(out, type);
    put_u32le(out + 4, rows);
    put_u32le(out + 8, cols);
    put_u32le(out + 12, 0);
    put_u32le(out + 16, (uint32_t)l);
    memcpy(out + 20, name, l);
    return 20 + l;
}

size_t gb_io_mat4_sum_announce(unsigned char *out)
{
    const size_t t = sizeof GB_IO_MAT4_SUM_TEXT - 1;
    _Static_assert(20 + sizeof GB_IO_MAT4_SUM_ANNOUNCE + sizeof GB_IO_MAT4_SUM_TEXT - 1 <= 128,
                   "the announcement fits in the first 128 bytes");
    /* type 51: uint8 (P 5) text (T 1), as libmatio writes a v4 string */
    size_t k = mat4_head(out, 51, 1, (uint32_t)t, GB_IO_MAT4_SUM_ANNOUNCE);
    memcpy(out + k, GB_IO_MAT4_SUM_TEXT, t);
    return k + t;
}

void gb_io_mat4_sum_trailer(unsigned char out[GB_IO_MAT4_SUM_BYTES], uint32_t crc)
{
    _Static_assert(20 + sizeof GB_IO_MAT4_SUM_NAME + 8 == GB_IO_MAT4_SUM_BYTES, "the trailer's size");
    size_t k = mat4_head(out, 0, 1, 1, GB_IO_MAT4_SUM_NAME);   /* a double, full */
    const double x = (double)crc;
    uint64_t u;
    memcpy(&u, &x, 8);
    put_u32le(out + k, (uint32_t)u);
    put_u32le(out + k + 4, (uint32_t)(u >> 32));
}

int gb_io_mat4_sum_check(const char *path, off_t size, const unsigned char *head, size_t n)
{
    unsigned char ann[128], tr[GB_IO_MAT4_SUM_BYTES], tail[GB_IO_MAT4_SUM_BYTES];
    const size_t na = gb_io_mat4_sum_announce(ann);
    const int announced = n >= na && (off_t)na <= size && memcmp(head, ann, na) == 0;
    gb_io_mat4_sum_trailer(tr, 0);
    const size_t fixed = GB_IO_MAT4_SUM_BYTES - 8;   /* the header and name: the value is the sum */
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    int trailed = 0;
    if (size >= GB_IO_MAT4_SUM_BYTES) {
        ssize_t got = pread(fd, tail, sizeof tail, size - GB_IO_MAT4_SUM_BYTES);
        trailed = got == (ssize_t)sizeof tail && memcmp(tail, tr, fixed) == 0;
    }
    int rc = GB_OK;
    if (!announced && !trailed) {
        rc = GB_OK;   /* another writer's file, or ours before the checksum: read as it is */
    } else if (!trailed) {
        rc = gb_error_set(GB_EDATA, "'%s': its checksum variable '" GB_IO_MAT4_SUM_NAME "' is missing or "
                          "damaged (the file announces it in '" GB_IO_MAT4_SUM_ANNOUNCE "'): the file is "
                          "truncated or corrupt; copy it again from its source", path);
    } else if (gb_io_isolated_child() && size > ((off_t)256 << 20)) {
        rc = GB_OK;   /* as gb_io_mat_sum_check: a large file is verified by the parent */
    } else {
        double x;
        uint64_t u = 0;
        for (int b = 7; b >= 0; b--)
            u = u << 8 | tail[fixed + b];
        memcpy(&x, &u, 8);
        if (!(x >= 0.0 && x <= 4294967295.0) || x != (double)(uint32_t)x)
            rc = gb_error_set(GB_EDATA, "'%s': its checksum variable '" GB_IO_MAT4_SUM_NAME "' is not a "
                              "32-bit value: the file is corrupt", path);
        else
            rc = gb_io_crc32_verify_value(fd, 0, size - GB_IO_MAT4_SUM_BYTES, (uint32_t)x, path,
                                          "variable '" GB_IO_MAT4_SUM_NAME "'");
    }
    close(fd);
    return rc;
}
