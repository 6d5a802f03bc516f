/* Outputs are written to a temporary name beside the target and renamed into place:
 * a run that fails part way leaves nothing half-written (SPEC section 7). */
#include "gearbench/output.h"
#include "gearbench/error.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct gb_atomic_file {
    FILE *fp;
    char *path;
    char *temp;
};

gb_atomic_file *gb_atomic_open(const char *path)
{
    if (path == NULL || path[0] == '\0') {
        gb_error_set(GB_EINVAL, "empty output path");
        return NULL;
    }
    gb_atomic_file *f = calloc(1, sizeof *f);
    size_t len = strlen(path);
    if (f == NULL || (f->path = strdup(path)) == NULL || (f->temp = malloc(len + 32)) == NULL) {
        if (f != NULL) { free(f->path); free(f); }
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    const char *slash = strrchr(path, '/');
    size_t dir_len = slash != NULL ? (size_t)(slash - path) + 1 : 0;
    snprintf(f->temp, len + 32, "%.*s.%s.tmp.XXXXXX", (int)dir_len, path, path + dir_len);
    int fd = mkstemp(f->temp);
    if (fd < 0) {
        gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, strerror(errno));
        free(f->temp); free(f->path); free(f);
        return NULL;
    }
    fchmod(fd, 0644);
    f->fp = fdopen(fd, "wb");
    if (f->fp == NULL) {
        gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, strerror(errno));
        close(fd); unlink(f->temp);
        free(f->temp); free(f->path); free(f);
        return NULL;
    }
    return f;
}

FILE *gb_atomic_stream(gb_atomic_file *f) { return f->fp; }

const char *gb_atomic_temp_path(const gb_atomic_file *f) { return f->temp; }

static void atomic_free(gb_atomic_file *f)
{
    free(f->temp);
    free(f->path);
    free(f);
}

int gb_atomic_commit(gb_atomic_file *f)
{
    int rc = GB_OK;
    int write_failed = fflush(f->fp) != 0 || ferror(f->fp);
    int err = errno;
    if (fclose(f->fp) != 0 && !write_failed) { write_failed = 1; err = errno; }
    if (write_failed) {
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", f->path, strerror(err));
    } else if (rename(f->temp, f->path) != 0) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", f->path, strerror(errno));
    }
    if (rc != GB_OK)
        unlink(f->temp);
    atomic_free(f);
    return rc;
}

void gb_atomic_abort(gb_atomic_file *f)
{
    if (f == NULL)
        return;
    fclose(f->fp);
    unlink(f->temp);
    atomic_free(f);
}

int gb_mkdir_p(const char *path)
{
    char *buf = strdup(path);
    if (buf == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (char *p = buf + 1; ; p++) {
        if (*p == '/' || *p == '\0') {
            char saved = *p;
            *p = '\0';
            if (mkdir(buf, 0755) != 0 && errno != EEXIST) {
                int rc = gb_error_set(GB_ECANTCREAT, "cannot create folder '%s': %s", buf, strerror(errno));
                free(buf);
                return rc;
            }
            *p = saved;
            if (saved == '\0')
                break;
        }
    }
    struct stat st;
    int ok = stat(path, &st) == 0 && S_ISDIR(st.st_mode) && access(path, W_OK) == 0;
    free(buf);
    if (!ok)
        return gb_error_set(GB_ECANTCREAT, "cannot write to folder '%s'", path);
    return GB_OK;
}
