/* Outputs are written to a temporary name beside the target and renamed into place,
 * as a database commits: only a regular file is ever replaced (never a device, FIFO,
 * symlink or folder), the new file gets the old one's mode (a new one 0666 less the
 * umask), and file and folder are fsync'ed before the rename counts as done, so a run
 * that fails or is killed part way leaves the old file or the new one, whole. The
 * temporary name carries the writer's process id (".NAME.tmp.PID.XXXXXX"): the next
 * open of NAME removes the ones of this user whose process is gone (a killed run's). */
#include "gearbench/output.h"
#include "gearbench/error.h"
#include "signal_cleanup.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct gb_atomic_file {
    FILE *fp;
    char *path;
    char *temp;
    int slot;        /* in the signal clean-up table (signal_cleanup.h), or -1 */
};

/* The process's umask, read once without changing it where /proc says it (Linux 4.7
 * on), else by the set-and-restore that umask(2) offers, before any thread writes. */
static mode_t process_umask;
static void read_umask(void)
{
    FILE *fp = fopen("/proc/self/status", "r");
    char line[256];
    int found = 0;
    while (fp != NULL && fgets(line, sizeof line, fp) != NULL)
        if (strncmp(line, "Umask:", 6) == 0) {
            process_umask = (mode_t)strtoul(line + 6, NULL, 8) & 0777;
            found = 1;
            break;
        }
    if (fp != NULL)
        fclose(fp);
    if (!found) {
        process_umask = umask(022);
        umask(process_umask);
    }
}

/* What the target is now: GB_OK with the mode the new file should get, or
 * GB_ECANTCREAT for anything but a regular file or nothing. */
static int target_mode(const char *path, mode_t *mode)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, read_umask);
    struct stat st;
    if (lstat(path, &st) != 0) {
        if (errno != ENOENT)
            return gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, strerror(errno));
        *mode = 0666 & ~process_umask;
        return GB_OK;
    }
    const char *what = S_ISLNK(st.st_mode) ? "a symbolic link" : S_ISDIR(st.st_mode) ? "a folder"
                       : S_ISFIFO(st.st_mode) ? "a FIFO" : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)
                       ? "a device" : S_ISSOCK(st.st_mode) ? "a socket" : NULL;
    if (what != NULL)
        return gb_error_set(GB_ECANTCREAT, "refusing to replace '%s': it is %s, not a regular file; "
                            "remove it or choose another output name", path, what);
    *mode = st.st_mode & 07777;
    return GB_OK;
}

/* fsync the folder holding `path`, so that a rename into it survives a crash. */
static int sync_folder(const char *path)
{
    const char *slash = strrchr(path, '/');
    char dir[PATH_MAX];   /* no allocation: this runs after the rename */
    size_t n = slash == NULL ? 0 : slash == path ? 1 : (size_t)(slash - path);
    if (n >= sizeof dir) {
        errno = ENAMETOOLONG;
        return -1;
    }
    if (n == 0)
        strcpy(dir, ".");
    else {
        memcpy(dir, path, n);
        dir[n] = '\0';
    }
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    /* Some filesystems cannot sync a folder (EINVAL): nothing more can be done there. */
    int rc = fsync(fd) != 0 && errno != EINVAL ? -1 : 0;
    close(fd);
    return rc;
}

/* Remove ".NAME.tmp.PID.XXXXXX" beside `path` left by a process of this user that no
 * longer runs (killed part way). A live writer's file is never touched. */
static void clean_leftovers(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *name = slash ? slash + 1 : path;
    char *dir = slash == NULL ? strdup(".") : slash == path ? strdup("/") : strndup(path, (size_t)(slash - path));
    if (dir == NULL)
        return;
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    free(dir);
    DIR *d = dfd >= 0 ? fdopendir(dfd) : NULL;
    if (d == NULL) {
        if (dfd >= 0)
            close(dfd);
        return;
    }
    size_t n = strlen(name);
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        const char *s = e->d_name;
        if (s[0] != '.' || strncmp(s + 1, name, n) != 0 || strncmp(s + 1 + n, ".tmp.", 5) != 0)
            continue;
        char *end;
        const char *p = s + n + 6;
        if (*p < '1' || *p > '9')
            continue;
        long pid = strtol(p, &end, 10);
        if (*end != '.' || strlen(end + 1) != 6 || pid <= 0 || pid == (long)getpid())
            continue;
        struct stat st;
        if (fstatat(dfd, s, &st, AT_SYMLINK_NOFOLLOW) != 0 || !S_ISREG(st.st_mode) || st.st_uid != getuid())
            continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
            continue;   /* the writer may still be running */
        unlinkat(dfd, s, 0);
    }
    closedir(d);
}

gb_atomic_file *gb_atomic_open(const char *path)
{
    if (path == NULL || path[0] == '\0') {
        gb_error_set(GB_EINVAL, "empty output path");
        return NULL;
    }
    mode_t mode;
    if (target_mode(path, &mode) != GB_OK)
        return NULL;
    gb_atomic_file *f = calloc(1, sizeof *f);
    size_t len = strlen(path);
    if (f == NULL || (f->path = strdup(path)) == NULL || (f->temp = malloc(len + 48)) == NULL) {
        if (f != NULL) { free(f->path); free(f); }
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    clean_leftovers(path);
    const char *slash = strrchr(path, '/');
    size_t dir_len = slash != NULL ? (size_t)(slash - path) + 1 : 0;
    snprintf(f->temp, len + 48, "%.*s.%s.tmp.%ld.XXXXXX", (int)dir_len, path, path + dir_len, (long)getpid());
    int fd = mkstemp(f->temp);
    if (fd < 0) {
        gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, strerror(errno));
        free(f->temp); free(f->path); free(f);
        return NULL;
    }
    fchmod(fd, mode);
    f->fp = fdopen(fd, "wb");
    if (f->fp == NULL) {
        gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", path, strerror(errno));
        close(fd); unlink(f->temp);
        free(f->temp); free(f->path); free(f);
        return NULL;
    }
    f->slot = gb_io_cleanup_register(f->temp);   /* a SIGINT/SIGTERM removes it */
    return f;
}

FILE *gb_atomic_stream(gb_atomic_file *f) { return f->fp; }

const char *gb_atomic_temp_path(const gb_atomic_file *f) { return f->temp; }

static void atomic_free(gb_atomic_file *f)
{
    gb_io_cleanup_release(f->slot);
    free(f->temp);
    free(f->path);
    free(f);
}

int gb_atomic_commit(gb_atomic_file *f)
{
    int rc = GB_OK, renamed = 0;
    int write_failed = fflush(f->fp) != 0 || ferror(f->fp) || fsync(fileno(f->fp)) != 0;
    int err = errno;
    if (fclose(f->fp) != 0 && !write_failed) { write_failed = 1; err = errno; }
    mode_t mode;
    if (write_failed) {
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", f->path, strerror(err));
    } else if (target_mode(f->path, &mode) != GB_OK) {
        rc = gb_error_code();   /* something not a regular file appeared meanwhile */
    } else if (rename(f->temp, f->path) != 0) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot create '%s': %s", f->path, strerror(errno));
    } else if ((renamed = 1) && sync_folder(f->path) != 0) {
        rc = gb_error_set(GB_EIO, "cannot write '%s': syncing its folder failed: %s", f->path,
                          strerror(errno));
    }
    if (!renamed)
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
