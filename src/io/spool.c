/* src/io/spool.c — scratch files and copies for the streamed writers (spool.h). */
#include "spool.h"
#include "checksum.h"
#include "gearbench/error.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

FILE *gb_io_unnamed_beside(const char *path)
{
    char dir[4096];
    const char *slash = strrchr(path, '/');
    if (slash == NULL)
        snprintf(dir, sizeof dir, ".");
    else
        snprintf(dir, sizeof dir, "%.*s", slash == path ? 1 : (int)(slash - path), path);
    int fd = open(dir, O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
    if (fd < 0) {
        char name[4200];
        snprintf(name, sizeof name, "%s/.gearbench-spool.XXXXXX", dir);
        fd = mkostemp(name, O_CLOEXEC);
        if (fd >= 0)
            unlink(name);
    }
    FILE *fp = fd >= 0 ? fdopen(fd, "w+b") : NULL;
    if (fp == NULL && fd >= 0)
        close(fd);
    return fp;
}

int gb_io_copy_fd(int from, int to, off_t len, const char *path, uint32_t *crc)
{
    enum { PIECE = 1 << 20 };
    off_t in = 0;
    /* in the kernel when nothing needs to see the bytes */
    while (crc == NULL && in < len) {
        ssize_t k = copy_file_range(from, &in, to, NULL, (size_t)(len - in), 0);
        if (k > 0 || (k < 0 && errno == EINTR))
            continue;
        if (k < 0 && errno != EXDEV && errno != ENOSYS && errno != EINVAL && errno != EOPNOTSUPP)
            return gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
        break;   /* not here: by read and write */
    }
    char *buf = in < len ? malloc(PIECE) : NULL;
    if (in < len && buf == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    while (in < len) {
        ssize_t got = pread(from, buf, len - in < PIECE ? (size_t)(len - in) : PIECE, in);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0) {
            free(buf);
            return gb_error_set(GB_EIO, "cannot write '%s': %s", path,
                                got < 0 ? strerror(errno) : "its scratch file ended early");
        }
        if (crc != NULL)
            *crc = gb_io_crc32(*crc, buf, (size_t)got);
        for (ssize_t done = 0; done < got;) {
            ssize_t w = write(to, buf + done, (size_t)(got - done));
            if (w < 0 && errno == EINTR)
                continue;
            if (w <= 0) {
                free(buf);
                return gb_error_set(GB_EIO, "cannot write '%s': %s", path, strerror(errno));
            }
            done += w;
        }
        in += got;
    }
    free(buf);
    return GB_OK;
}

typedef struct piece {
    off_t at, len;
} piece;

struct gb_io_spool {
    char *path;
    FILE *fp;
    off_t end;          /* bytes written */
    size_t n;
    piece **p;          /* [n]: each stream's pieces */
    size_t *np, *cap;
};

gb_io_spool *gb_io_spool_create(const char *path, size_t n_streams)
{
    gb_io_spool *s = calloc(1, sizeof *s);
    if (s == NULL || (s->path = strdup(path)) == NULL || (s->p = calloc(n_streams + 1, sizeof *s->p)) == NULL ||
        (s->np = calloc(n_streams + 1, sizeof *s->np)) == NULL ||
        (s->cap = calloc(n_streams + 1, sizeof *s->cap)) == NULL) {
        gb_io_spool_destroy(s);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->n = n_streams;
    if ((s->fp = gb_io_unnamed_beside(path)) == NULL) {
        gb_error_set(GB_ECANTCREAT, "cannot create a scratch file beside '%s': %s", path, strerror(errno));
        gb_io_spool_destroy(s);
        return NULL;
    }
    return s;
}

int gb_io_spool_write(gb_io_spool *s, size_t i, const void *p, size_t n)
{
    if (n == 0)
        return GB_OK;
    if (fwrite(p, 1, n, s->fp) != n)
        return gb_error_set(GB_EIO, "cannot write a scratch file beside '%s': %s", s->path, strerror(errno));
    piece *last = s->np[i] > 0 ? &s->p[i][s->np[i] - 1] : NULL;
    if (last != NULL && last->at + last->len == s->end) {
        last->len += (off_t)n;
    } else {
        if (s->np[i] == s->cap[i]) {
            size_t c = s->cap[i] ? 2 * s->cap[i] : 8;
            piece *q = realloc(s->p[i], c * sizeof *q);
            if (q == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
            s->p[i] = q;
            s->cap[i] = c;
        }
        s->p[i][s->np[i]++] = (piece){ s->end, (off_t)n };
    }
    s->end += (off_t)n;
    return GB_OK;
}

int gb_io_spool_copy(gb_io_spool *s, size_t i, int to, uint32_t *crc)
{
    if (fflush(s->fp) != 0)
        return gb_error_set(GB_EIO, "cannot write a scratch file beside '%s': %s", s->path, strerror(errno));
    const int from = fileno(s->fp);
    for (size_t k = 0; k < s->np[i]; k++) {
        /* gb_io_copy_fd copies from offset 0: a piece by pread and write */
        enum { PIECE = 1 << 20 };
        const piece *p = &s->p[i][k];
        if (p->at == 0 && k == 0 && s->np[i] == 1) {
            int rc = gb_io_copy_fd(from, to, p->len, s->path, crc);
            if (rc != GB_OK)
                return rc;
            continue;
        }
        char *buf = malloc(p->len < PIECE ? (size_t)p->len : PIECE);
        if (buf == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (off_t done = 0; done < p->len;) {
            size_t want = p->len - done < PIECE ? (size_t)(p->len - done) : PIECE;
            ssize_t got = pread(from, buf, want, p->at + done);
            if (got < 0 && errno == EINTR)
                continue;
            if (got <= 0) {
                free(buf);
                return gb_error_set(GB_EIO, "cannot write '%s': its scratch file: %s", s->path,
                                    got < 0 ? strerror(errno) : "ended early");
            }
            if (crc != NULL)
                *crc = gb_io_crc32(*crc, buf, (size_t)got);
            for (ssize_t w = 0; w < got;) {
                ssize_t k2 = write(to, buf + w, (size_t)(got - w));
                if (k2 < 0 && errno == EINTR)
                    continue;
                if (k2 <= 0) {
                    free(buf);
                    return gb_error_set(GB_EIO, "cannot write '%s': %s", s->path, strerror(errno));
                }
                w += k2;
            }
            done += got;
        }
        free(buf);
    }
    return GB_OK;
}

void gb_io_spool_destroy(gb_io_spool *s)
{
    if (s == NULL)
        return;
    if (s->fp != NULL)
        fclose(s->fp);
    for (size_t i = 0; s->p != NULL && i < s->n; i++)
        free(s->p[i]);
    free(s->p);
    free(s->np);
    free(s->cap);
    free(s->path);
    free(s);
}
