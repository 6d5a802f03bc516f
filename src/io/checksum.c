/* src/io/checksum.c — CRC-32 of buffers and of files read in pieces (checksum.h). */
#include "checksum.h"
#include "gearbench/error.h"

#include <errno.h>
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
    enum { PIECE = 1 << 20 };
    unsigned char *buf = malloc(PIECE);
    if (buf == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    uint32_t c = 0;
    int rc = GB_OK;
    for (off_t at = 0; at < len;) {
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
