/* An output folder committed in one step, as a database commits (docs/robustness.md,
 * "Outputs and faults"). The outputs are written into BASE.tmp.XXXXXX beside DIR;
 * the files of the old DIR that the run does not write again (the user's own, an
 * earlier run's) are carried into it as hard links (copies where linking is refused);
 * then one rename publishes the new set:
 *   - DIR absent: rename(BASE.tmp.X, DIR);
 *   - DIR a folder: renameat2(RENAME_EXCHANGE) swaps the two names at once, and the old
 *     set, now called BASE.tmp.X, is removed;
 *   - where the filesystem has no RENAME_EXCHANGE (NFS, CIFS, some FUSE, or forced with
 *     GEARBENCH_NO_RENAME_EXCHANGE=1): DIR becomes a symbolic link to a complete version
 *     folder .BASE.v.X, and a commit renames a new link over it. A folder that is still
 *     a real folder is moved to .BASE.v.Y first (the only moment DIR is absent; a run
 *     killed there is rolled back by the next run, which links DIR to that version).
 * A reader of DIR sees the old set or the new one, never a mix. An advisory lock
 * (flock on .BASE.lock beside DIR) is held from begin to commit, so a second writer
 * fails at once (GB_EBUSY, exit 75). Under the lock, the leftovers of a killed run into
 * the same DIR (BASE.tmp.XXXXXX, .BASE.v.XXXXXX not linked, owned by this user) are
 * removed. */
#include "gearbench/error.h"
#include "gearbench/output.h"
#include "signal_cleanup.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>


struct gb_output_dir {
    char *dir;       /* as given, trailing slashes removed */
    char *parent;    /* the folder holding it */
    char *base;      /* its name there */
    char *temp;      /* parent/BASE.tmp.XXXXXX, the folder written to */
    int pfd;         /* the parent, open */
    int lockfd;      /* .BASE.lock, flock'ed */
    int slot;        /* in the signal clean-up table, or -1 */
};

/* ---- names -------------------------------------------------------------------------- */
static int is_suffix6(const char *s)
{
    size_t i = 0;
    for (; s[i] != '\0'; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')))
            return 0;
    }
    return i == 6;
}

/* "BASE.tmp.XXXXXX": a folder being built, an old set being removed, a link not yet
 * published. */
static int is_temp_name(const char *name, const char *base)
{
    size_t n = strlen(base);
    return strncmp(name, base, n) == 0 && strncmp(name + n, ".tmp.", 5) == 0 && is_suffix6(name + n + 5);
}

/* ".BASE.v.XXXXXX": a complete version (the fallback's link target). */
static int is_version_name(const char *name, const char *base)
{
    size_t n = strlen(base);
    return name[0] == '.' && strncmp(name + 1, base, n) == 0 && strncmp(name + 1 + n, ".v.", 3) == 0 &&
           is_suffix6(name + n + 4);
}

static void random_suffix(char out[7])
{
    static const char set[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    static unsigned long long state;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    state ^= (unsigned long long)ts.tv_nsec * 0x9E3779B97F4A7C15ull ^ (unsigned long long)getpid() << 32 ^
             (unsigned long long)ts.tv_sec;
    for (int i = 0; i < 6; i++) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        out[i] = set[(state >> 33) % (sizeof set - 1)];
    }
    out[6] = '\0';
}

/* Move `name` out of the way to a fresh BASE.tmp.XXXXXX name and remove it there, so
 * that a kill during the removal leaves only a name the next run recognises as junk. */
static void discard(int pfd, const char *base, const char *name)
{
    char junk[NAME_MAX + 1];
    for (int tries = 0; tries < 16; tries++) {
        char sfx[7];
        random_suffix(sfx);
        if (snprintf(junk, sizeof junk, "%s.tmp.%s", base, sfx) >= (int)sizeof junk)
            break;
        struct stat st;
        if (fstatat(pfd, junk, &st, AT_SYMLINK_NOFOLLOW) == 0)
            continue;
        if (renameat(pfd, name, pfd, junk) == 0) {
            gb_io_remove_entry(pfd, junk);
            return;
        }
        break;
    }
    gb_io_remove_entry(pfd, name);
}

static mode_t process_umask(void)
{
    static mode_t m = (mode_t)-1;
    if (m == (mode_t)-1) {
        FILE *fp = fopen("/proc/self/status", "r");
        char line[256];
        while (fp != NULL && fgets(line, sizeof line, fp) != NULL)
            if (strncmp(line, "Umask:", 6) == 0) {
                m = (mode_t)strtoul(line + 6, NULL, 8) & 0777;
                break;
            }
        if (fp != NULL)
            fclose(fp);
        if (m == (mode_t)-1) {
            m = umask(022);
            umask(m);
        }
    }
    return m;
}

static int no_symlinks(int err)
{
    return err == EPERM || err == ENOTSUP || err == ENOSYS;
}

/* Make a symbolic link `name` -> `target` in pfd (GEARBENCH_NO_SYMLINK=1 pretends the
 * filesystem has none, to test that path). */
static int make_link(int pfd, const char *target, const char *name)
{
    const char *force = getenv("GEARBENCH_NO_SYMLINK");
    if (force != NULL && force[0] != '\0' && strcmp(force, "0") != 0) {
        errno = EPERM;
        return -1;
    }
    return symlinkat(target, pfd, name);
}

/* The name of the version a link of ours points to, or NULL (not ours). */
static int read_own_link(int pfd, const char *base, char *target, size_t size)
{
    ssize_t n = readlinkat(pfd, base, target, size - 1);
    if (n <= 0)
        return 0;
    target[n] = '\0';
    struct stat st;
    return is_version_name(target, base) && fstatat(pfd, target, &st, AT_SYMLINK_NOFOLLOW) == 0 &&
           S_ISDIR(st.st_mode) && st.st_uid == getuid();
}

/* Under the lock: no other gearbench writes this DIR, so every temporary name of ours
 * is a leftover. If DIR is missing but a complete version exists (a run killed while
 * converting a folder to the linked form), link DIR to it first (roll back). */
static void clean_leftovers(int pfd, const char *base)
{
    int dfd = dup(pfd);
    if (dfd < 0)
        return;
    DIR *d = fdopendir(dfd);
    if (d == NULL) {
        close(dfd);
        return;
    }
    char linked[NAME_MAX + 1] = "";
    struct stat st;
    int present = fstatat(pfd, base, &st, AT_SYMLINK_NOFOLLOW) == 0;
    if (present && S_ISLNK(st.st_mode) && !read_own_link(pfd, base, linked, sizeof linked))
        linked[0] = '\0';
    char newest[NAME_MAX + 1] = "";
    struct timespec newest_t = {0, 0};
    char **junk = NULL;
    size_t n_junk = 0;
    struct dirent *e;
    uid_t me = getuid();
    while ((e = readdir(d)) != NULL) {
        int temp = is_temp_name(e->d_name, base), version = is_version_name(e->d_name, base);
        if (!temp && !version)
            continue;
        if (fstatat(pfd, e->d_name, &st, AT_SYMLINK_NOFOLLOW) != 0 || st.st_uid != me)
            continue;
        if (version && strcmp(e->d_name, linked) == 0)
            continue;
        if (version && !present && S_ISDIR(st.st_mode) &&
            (st.st_mtim.tv_sec > newest_t.tv_sec ||
             (st.st_mtim.tv_sec == newest_t.tv_sec && st.st_mtim.tv_nsec > newest_t.tv_nsec) ||
             newest[0] == '\0')) {
            strcpy(newest, e->d_name);
            newest_t = st.st_mtim;
        }
        char **grown = realloc(junk, (n_junk + 1) * sizeof *junk);
        if (grown == NULL)
            break;
        junk = grown;
        if ((junk[n_junk] = strdup(e->d_name)) != NULL)
            n_junk++;
    }
    closedir(d);
    if (newest[0] != '\0') {
        /* roll back: DIR -> the newest complete version */
        char link[NAME_MAX + 1], sfx[7];
        random_suffix(sfx);
        snprintf(link, sizeof link, "%s.tmp.%s", base, sfx);
        if (make_link(pfd, newest, link) == 0) {
            if (renameat(pfd, link, pfd, base) != 0)
                unlinkat(pfd, link, 0);
        } else if (no_symlinks(errno) && renameat(pfd, newest, pfd, base) == 0) {
            newest[0] = '\0';   /* it is DIR now, nothing to keep */
        }
    }
    for (size_t i = 0; i < n_junk; i++) {
        if (strcmp(junk[i], newest) != 0 || newest[0] == '\0')
            discard(pfd, base, junk[i]);
        free(junk[i]);
    }
    free(junk);
}

static void output_dir_free(gb_output_dir *d)
{
    if (d->lockfd >= 0)
        close(d->lockfd);   /* releases the flock */
    if (d->pfd >= 0)
        close(d->pfd);
    gb_io_cleanup_release(d->slot);
    free(d->dir);
    free(d->parent);
    free(d->base);
    free(d->temp);
    free(d);
}

static int split_path(gb_output_dir *d)
{
    size_t len = strlen(d->dir);
    while (len > 1 && d->dir[len - 1] == '/')
        d->dir[--len] = '\0';
    const char *slash = strrchr(d->dir, '/');
    const char *name = slash ? slash + 1 : d->dir;
    if (strcmp(name, ".") == 0 || strcmp(name, "..") == 0 || strcmp(d->dir, "/") == 0) {
        /* "." or "x/..": the folder by its real name */
        char real[PATH_MAX];
        if (realpath(d->dir, real) == NULL)
            return gb_error_set(GB_ECANTCREAT, "cannot use output folder '%s': %s", d->dir, strerror(errno));
        if (strcmp(real, "/") == 0)
            return gb_error_set(GB_ECANTCREAT, "cannot use '/' as an output folder: it cannot be replaced");
        char *r = strrchr(real, '/');
        d->parent = r == real ? strdup("/") : strndup(real, (size_t)(r - real));
        d->base = strdup(r + 1);
    } else {
        d->parent = slash == NULL ? strdup(".") : slash == d->dir ? strdup("/")
                    : strndup(d->dir, (size_t)(slash - d->dir));
        d->base = strdup(name);
    }
    if (d->parent == NULL || d->base == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    if (strlen(d->base) + 16 > NAME_MAX)
        return gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': its name is too long", d->dir);
    return GB_OK;
}

/* Is the folder `st` the current folder or one above it? Replacing it would leave the
 * process (and the shell that started it) in a removed folder. */
static int holds_cwd(const struct stat *st)
{
    int fd = open(".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    for (int depth = 0; fd >= 0 && depth < 256; depth++) {
        struct stat c;
        if (fstat(fd, &c) != 0)
            break;
        if (c.st_dev == st->st_dev && c.st_ino == st->st_ino) {
            close(fd);
            return 1;
        }
        int up = openat(fd, "..", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        struct stat u;
        if (up < 0 || fstat(up, &u) != 0 || (u.st_dev == c.st_dev && u.st_ino == c.st_ino)) {
            if (up >= 0)
                close(up);
            break;   /* the root */
        }
        close(fd);
        fd = up;
    }
    if (fd >= 0)
        close(fd);
    return 0;
}

/* What DIR is now: 0 absent, 1 a folder, 2 a link of ours; else an error is set. */
static int target_kind(const gb_output_dir *d, int *kind)
{
    struct stat st;
    if (fstatat(d->pfd, d->base, &st, AT_SYMLINK_NOFOLLOW) != 0) {
        if (errno == ENOENT) {
            *kind = 0;
            return GB_OK;
        }
        return gb_error_set(GB_ECANTCREAT, "cannot use output folder '%s': %s", d->dir, strerror(errno));
    }
    if (S_ISDIR(st.st_mode)) {
        if (holds_cwd(&st))
            return gb_error_set(GB_ECANTCREAT, "cannot replace output folder '%s': it holds the current "
                                "folder, and an output folder is replaced as a whole; run from outside it "
                                "or choose another output folder", d->dir);
        if (faccessat(d->pfd, d->base, W_OK, AT_EACCESS) != 0)
            return gb_error_set(GB_ECANTCREAT, "cannot write to folder '%s': %s", d->dir, strerror(errno));
        *kind = 1;
        return GB_OK;
    }
    if (S_ISLNK(st.st_mode)) {
        char target[PATH_MAX];
        if (read_own_link(d->pfd, d->base, target, sizeof target)) {
            *kind = 2;
            return GB_OK;
        }
        ssize_t n = readlinkat(d->pfd, d->base, target, sizeof target - 1);
        target[n > 0 ? n : 0] = '\0';
        return gb_error_set(GB_ECANTCREAT, "refusing to replace '%s': it is a symbolic link to '%s', not an "
                            "output folder gearbench made; remove it or choose another output folder",
                            d->dir, target);
    }
    const char *what = S_ISFIFO(st.st_mode) ? "a FIFO" : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                       : S_ISSOCK(st.st_mode) ? "a socket" : "a file";
    return gb_error_set(GB_ECANTCREAT, "cannot write to '%s': it exists and is %s, not a folder; remove it or "
                        "choose another output folder", d->dir, what);
}

gb_output_dir *gb_output_dir_begin(const char *dir)
{
    if (dir == NULL || dir[0] == '\0') {
        gb_error_set(GB_EINVAL, "no output folder given");
        return NULL;
    }
    gb_output_dir *d = calloc(1, sizeof *d);
    if (d == NULL || (d->dir = strdup(dir)) == NULL) {
        free(d);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    d->pfd = d->lockfd = d->slot = -1;
    if (split_path(d) != GB_OK)
        goto fail;
    d->pfd = open(d->parent, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (d->pfd < 0 && errno == ENOENT) {
        /* parents are created like mkdir -p (an empty parent may stay behind) */
        if (gb_mkdir_p(d->parent) != GB_OK) {
            gb_error_prefix("cannot create output folder '%s': ", d->dir);
            goto fail;
        }
        d->pfd = open(d->parent, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    }
    if (d->pfd < 0) {
        gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': %s: %s", d->dir, d->parent,
                     strerror(errno));
        goto fail;
    }
    int kind;
    if (target_kind(d, &kind) != GB_OK)
        goto fail;
    char lock[NAME_MAX + 1];
    snprintf(lock, sizeof lock, ".%s.lock", d->base);
    d->lockfd = openat(d->pfd, lock, O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (d->lockfd < 0) {
        gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': its lock file '%s/%s': %s", d->dir,
                     d->parent, lock, strerror(errno));
        goto fail;
    }
    if (flock(d->lockfd, LOCK_EX | LOCK_NB) != 0) {
        if (errno == EWOULDBLOCK)
            gb_error_set(GB_EBUSY, "another gearbench is writing '%s' (it holds '%s/%s'): wait until it "
                         "has finished, or choose another output folder", d->dir, d->parent, lock);
        else
            gb_error_set(GB_ECANTCREAT, "cannot lock output folder '%s' ('%s/%s'): %s", d->dir, d->parent,
                         lock, strerror(errno));
        goto fail;
    }
    clean_leftovers(d->pfd, d->base);
    size_t n = strlen(d->parent) + strlen(d->base) + 16;
    if ((d->temp = malloc(n)) == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    snprintf(d->temp, n, "%s/%s.tmp.XXXXXX", d->parent, d->base);
    if (mkdtemp(d->temp) == NULL) {
        gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': %s", d->dir, strerror(errno));
        free(d->temp);
        d->temp = NULL;
        goto fail;
    }
    d->slot = gb_io_cleanup_register(d->temp);
    return d;
fail:
    output_dir_free(d);
    return NULL;
}

const char *gb_output_dir_temp(const gb_output_dir *d)
{
    return d ? d->temp : NULL;
}

static const char *temp_name(const gb_output_dir *d)
{
    const char *s = strrchr(d->temp, '/');
    return s ? s + 1 : d->temp;
}

/* ---- carrying the old folder's other entries into the new one ----------------------- */
static int copy_file(int sfd, const char *name, int dfd, mode_t mode)
{
    int in = openat(sfd, name, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (in < 0)
        return -1;
    int out = openat(dfd, name, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode & 07777);
    if (out < 0) {
        close(in);
        return -1;
    }
    char buf[65536];
    ssize_t r;
    int rc = 0;
    while ((r = read(in, buf, sizeof buf)) != 0) {
        if (r < 0) {
            if (errno == EINTR)
                continue;
            rc = -1;
            break;
        }
        for (ssize_t off = 0; off < r;) {
            ssize_t w = write(out, buf + off, (size_t)(r - off));
            if (w < 0) {
                if (errno == EINTR)
                    continue;
                rc = -1;
                break;
            }
            off += w;
        }
        if (rc != 0)
            break;
    }
    if (rc == 0 && fsync(out) != 0)
        rc = -1;
    if (close(out) != 0)
        rc = -1;
    close(in);
    return rc;
}

/* Every entry of the old folder sfd missing in the new folder dfd is linked (or copied)
 * into it; folders present in both are merged the same way. `where` names sfd in
 * messages. */
static int carry_over(int sfd, int dfd, const char *where, int depth)
{
    int fd = dup(sfd);
    DIR *d = fd >= 0 ? fdopendir(fd) : NULL;
    if (d == NULL) {
        if (fd >= 0)
            close(fd);
        return gb_error_set(GB_EIO, "cannot read folder '%s': %s", where, strerror(errno));
    }
    int rc = GB_OK;
    struct dirent *e;
    while (rc == GB_OK && (e = readdir(d)) != NULL) {
        const char *name = e->d_name;
        if (strcmp(name, ".") == 0 || strcmp(name, "..") == 0)
            continue;
        struct stat so, sn;
        if (fstatat(sfd, name, &so, AT_SYMLINK_NOFOLLOW) != 0)
            continue;   /* gone meanwhile */
        int exists = fstatat(dfd, name, &sn, AT_SYMLINK_NOFOLLOW) == 0;
        if (S_ISDIR(so.st_mode)) {
            if (exists && !S_ISDIR(sn.st_mode))
                continue;   /* the new run writes a file there */
            if (depth <= 0) {
                rc = gb_error_set(GB_ECANTCREAT, "cannot carry '%s/%s' into the new output: folders nested "
                                  "too deep", where, name);
                break;
            }
            if (!exists && mkdirat(dfd, name, so.st_mode & 07777) != 0) {
                rc = gb_error_set(GB_ECANTCREAT, "cannot carry '%s/%s' into the new output: %s", where, name,
                                  strerror(errno));
                break;
            }
            int s2 = openat(sfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
            int d2 = openat(dfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
            if (s2 < 0 || d2 < 0) {
                rc = gb_error_set(GB_ECANTCREAT, "cannot carry '%s/%s' into the new output: %s", where, name,
                                  strerror(errno));
            } else {
                char sub[PATH_MAX];
                snprintf(sub, sizeof sub, "%s/%s", where, name);
                rc = carry_over(s2, d2, sub, depth - 1);
                if (rc == GB_OK && !exists)
                    fchmod(d2, so.st_mode & 07777);
            }
            if (s2 >= 0)
                close(s2);
            if (d2 >= 0)
                close(d2);
            continue;
        }
        if (exists)
            continue;   /* written again by this run */
        int ok;
        if (S_ISREG(so.st_mode)) {
            ok = linkat(sfd, name, dfd, name, 0) == 0 || copy_file(sfd, name, dfd, so.st_mode) == 0;
        } else if (S_ISLNK(so.st_mode)) {
            char target[PATH_MAX];
            ssize_t n = readlinkat(sfd, name, target, sizeof target - 1);
            ok = n >= 0;
            if (ok) {
                target[n] = '\0';
                ok = symlinkat(target, dfd, name) == 0;
            }
        } else if (S_ISFIFO(so.st_mode)) {
            ok = mkfifoat(dfd, name, so.st_mode & 07777) == 0;
        } else {
            ok = linkat(sfd, name, dfd, name, 0) == 0;   /* a socket or device: the same node */
        }
        if (!ok)
            rc = gb_error_set(GB_ECANTCREAT, "cannot carry '%s/%s' into the new output: %s", where, name,
                              strerror(errno));
    }
    closedir(d);
    return rc;
}

/* fsync every file and folder of the tree under fd, so the new set survives a crash. */
static int sync_tree(int fd, int depth)
{
    int dup_fd = dup(fd);
    DIR *d = dup_fd >= 0 ? fdopendir(dup_fd) : NULL;
    if (d == NULL) {
        if (dup_fd >= 0)
            close(dup_fd);
        return -1;
    }
    int rc = 0;
    struct dirent *e;
    while (rc == 0 && (e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        struct stat st;
        if (fstatat(fd, e->d_name, &st, AT_SYMLINK_NOFOLLOW) != 0)
            continue;
        if (!S_ISREG(st.st_mode) && !(S_ISDIR(st.st_mode) && depth > 0))
            continue;
        int f = openat(fd, e->d_name, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
        if (f < 0) {
            rc = -1;
            break;
        }
        if (S_ISDIR(st.st_mode))
            rc = sync_tree(f, depth - 1);
        else if (fsync(f) != 0 && errno != EINVAL)
            rc = -1;
        close(f);
    }
    closedir(d);
    if (rc == 0 && fsync(fd) != 0 && errno != EINVAL)
        rc = -1;
    return rc;
}

static int exchange(int pfd, const char *a, const char *b)
{
    const char *force = getenv("GEARBENCH_NO_RENAME_EXCHANGE");
    if (force != NULL && force[0] != '\0' && strcmp(force, "0") != 0) {
        errno = EINVAL;
        return -1;
    }
    return renameat2(pfd, a, pfd, b, RENAME_EXCHANGE);
}

/* The fallback: publish `version` (a complete folder, named .BASE.v.X) by renaming a
 * link to it over DIR. `kind` is what DIR is now. */
/* A filesystem with neither RENAME_EXCHANGE nor symbolic links (exFAT): DIR is moved
 * aside to a version name, the new version renamed to DIR, the old one removed. DIR is
 * absent between the two renames (never mixed); a run killed there is rolled back by
 * the next run, which renames the newest complete version to DIR. */
static int publish_by_two_renames(gb_output_dir *d, const char *version)
{
    char moved[NAME_MAX + 1], sfx[7];
    random_suffix(sfx);
    snprintf(moved, sizeof moved, ".%s.v.%s", d->base, sfx);
    if (renameat(d->pfd, d->base, d->pfd, moved) != 0)
        return gb_error_set(GB_ECANTCREAT, "cannot replace output folder '%s': %s", d->dir, strerror(errno));
    if (renameat(d->pfd, version, d->pfd, d->base) != 0) {
        int err = errno;
        renameat(d->pfd, moved, d->pfd, d->base);   /* back as it was */
        return gb_error_set(GB_ECANTCREAT, "cannot replace output folder '%s': %s", d->dir, strerror(err));
    }
    int rc = GB_OK;
    if (fsync(d->pfd) != 0 && errno != EINVAL)
        rc = gb_error_set(GB_EIO, "cannot write '%s': syncing its folder failed: %s", d->dir, strerror(errno));
    discard(d->pfd, d->base, moved);
    return rc;
}

static int publish_link(gb_output_dir *d, const char *version, int kind)
{
    char link[NAME_MAX + 1], old_version[NAME_MAX + 1] = "", moved[NAME_MAX + 1] = "";
    char sfx[7];
    int made = 0;
    for (int tries = 0; tries < 16 && !made; tries++) {
        random_suffix(sfx);
        snprintf(link, sizeof link, "%s.tmp.%s", d->base, sfx);
        if (make_link(d->pfd, version, link) == 0)
            made = 1;
        else if (errno != EEXIST)
            break;
    }
    if (!made && kind == 1 && no_symlinks(errno))
        return publish_by_two_renames(d, version);
    if (!made)
        return gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': a link beside it: %s", d->dir,
                            strerror(errno));
    if (kind == 2) {
        if (!read_own_link(d->pfd, d->base, old_version, sizeof old_version))
            old_version[0] = '\0';
    } else if (kind == 1) {
        /* the one moment DIR is absent: the next run rolls a kill here back */
        random_suffix(sfx);
        snprintf(moved, sizeof moved, ".%s.v.%s", d->base, sfx);
        if (renameat(d->pfd, d->base, d->pfd, moved) != 0) {
            int err = errno;
            unlinkat(d->pfd, link, 0);
            return gb_error_set(GB_ECANTCREAT, "cannot replace output folder '%s': %s", d->dir, strerror(err));
        }
    }
    if (renameat(d->pfd, link, d->pfd, d->base) != 0) {
        int err = errno;
        if (moved[0] != '\0')
            renameat(d->pfd, moved, d->pfd, d->base);   /* back as it was */
        unlinkat(d->pfd, link, 0);
        return gb_error_set(GB_ECANTCREAT, "cannot replace output folder '%s': %s", d->dir, strerror(err));
    }
    if (fsync(d->pfd) != 0 && errno != EINVAL)
        return gb_error_set(GB_EIO, "cannot write '%s': syncing its folder failed: %s", d->dir, strerror(errno));
    if (old_version[0] != '\0')
        discard(d->pfd, d->base, old_version);
    if (moved[0] != '\0')
        discard(d->pfd, d->base, moved);
    return GB_OK;
}

int gb_output_dir_commit(gb_output_dir *d)
{
    if (d == NULL)
        return gb_error_set(GB_EINVAL, "output folder: NULL handle");
    int rc = GB_OK, kind = 0;
    const char *tname = temp_name(d);
    int tfd = openat(d->pfd, tname, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (tfd < 0) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot read '%s': %s", d->temp, strerror(errno));
        goto out;
    }
    if ((rc = target_kind(d, &kind)) != GB_OK)
        goto out;
    struct stat st;
    mode_t mode = 0777 & ~process_umask();
    if (kind != 0 && fstatat(d->pfd, d->base, &st, 0) == 0)
        mode = st.st_mode & 07777;
    if (kind != 0) {
        int ofd = openat(d->pfd, d->base, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (ofd < 0) {
            rc = gb_error_set(GB_ECANTCREAT, "cannot read folder '%s': %s", d->dir, strerror(errno));
            goto out;
        }
        rc = carry_over(ofd, tfd, d->dir, 16);
        close(ofd);
        if (rc != GB_OK)
            goto out;
    }
    if (fchmod(tfd, mode) != 0) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': %s", d->dir, strerror(errno));
        goto out;
    }
    if (sync_tree(tfd, 16) != 0) {
        rc = gb_error_set(GB_EIO, "cannot write '%s': %s", d->dir, strerror(errno));
        goto out;
    }
    if (kind == 0) {
        if (renameat(d->pfd, tname, d->pfd, d->base) != 0) {
            rc = gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': %s", d->dir, strerror(errno));
            goto out;
        }
        if (fsync(d->pfd) != 0 && errno != EINVAL)
            rc = gb_error_set(GB_EIO, "cannot write '%s': syncing its folder failed: %s", d->dir,
                              strerror(errno));
        goto done;   /* the temporary name is gone */
    }
    char old_version[NAME_MAX + 1] = "";
    if (kind == 2 && !read_own_link(d->pfd, d->base, old_version, sizeof old_version))
        old_version[0] = '\0';
    if (exchange(d->pfd, tname, d->base) == 0) {
        /* the old set is now at the temporary name */
        if (fsync(d->pfd) != 0 && errno != EINVAL)
            rc = gb_error_set(GB_EIO, "cannot write '%s': syncing its folder failed: %s", d->dir,
                              strerror(errno));
        close(tfd);
        tfd = -1;
        gb_io_remove_entry(d->pfd, tname);
        if (old_version[0] != '\0')
            discard(d->pfd, d->base, old_version);
        goto done;
    }
    if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot replace output folder '%s': %s", d->dir, strerror(errno));
        goto out;
    }
    /* no RENAME_EXCHANGE here: a complete version, then a link renamed over DIR */
    char version[NAME_MAX + 1];
    snprintf(version, sizeof version, ".%s.v.%s", d->base, tname + strlen(d->base) + 5);
    if (renameat(d->pfd, tname, d->pfd, version) != 0) {
        rc = gb_error_set(GB_ECANTCREAT, "cannot create output folder '%s': %s", d->dir, strerror(errno));
        goto out;
    }
    rc = publish_link(d, version, kind);
    if (rc != GB_OK && rc != GB_EIO) {
        /* not published: the version goes */
        discard(d->pfd, d->base, version);
    }
    goto done;
out:
    if (tfd >= 0)
        close(tfd);
    tfd = -1;
    gb_io_remove_entry(d->pfd, tname);
done:
    if (tfd >= 0)
        close(tfd);
    output_dir_free(d);
    return rc;
}

void gb_output_dir_abort(gb_output_dir *d)
{
    if (d == NULL)
        return;
    gb_io_remove_entry(d->pfd, temp_name(d));
    output_dir_free(d);
}
