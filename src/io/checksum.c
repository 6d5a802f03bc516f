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
    uint32_t want, got;
    if (!gb_io_hex32((const unsigned char *)digits, &want))
        return gb_error_set(GB_EDATA, "'%s': its checksum (%s) is not 8 hex digits: the file is "
                            "corrupt", path, where);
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
