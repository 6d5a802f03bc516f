/* The temporary outputs a fatal signal removes (signal_cleanup.h): output folders being
 * built and files written under a temporary name. */
#include "gearbench/output.h"
#include "signal_cleanup.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <string.h>
#include <sys/syscall.h>
#include <unistd.h>

/* A slot's path is written before its flag is set and the flag cleared before the slot
 * is reused, so the handler sees either nothing or a whole path; registering is under a
 * lock (the files of a run may be opened on several threads). */
#define CLEANUP_SLOTS 64
static char cleanup_paths[CLEANUP_SLOTS][PATH_MAX];
static volatile sig_atomic_t cleanup_used[CLEANUP_SLOTS];
static pthread_mutex_t cleanup_lock = PTHREAD_MUTEX_INITIALIZER;

int gb_io_cleanup_register(const char *path)
{
    if (strlen(path) >= PATH_MAX)
        return -1;
    int slot = -1;
    pthread_mutex_lock(&cleanup_lock);
    for (int i = 0; i < CLEANUP_SLOTS && slot < 0; i++)
        if (!cleanup_used[i]) {
            strcpy(cleanup_paths[i], path);
            __atomic_thread_fence(__ATOMIC_SEQ_CST);
            cleanup_used[i] = 1;
            slot = i;
        }
    pthread_mutex_unlock(&cleanup_lock);
    return slot;
}

void gb_io_cleanup_release(int slot)
{
    if (slot >= 0 && slot < CLEANUP_SLOTS) {
        pthread_mutex_lock(&cleanup_lock);
        cleanup_used[slot] = 0;
        pthread_mutex_unlock(&cleanup_lock);
    }
}

/* Remove the tree under the open folder fd with system calls only (getdents64,
 * unlinkat, openat), so that a signal handler may call it. depth bounds the recursion. */
struct linux_dirent64 {
    unsigned long long d_ino;
    long long d_off;
    unsigned short d_reclen;
    unsigned char d_type;
    char d_name[];
};

static void remove_contents_fd(int fd, int depth)
{
    char buf[4096];
    for (int rounds = 0; rounds < 100000; rounds++) {
        long n = syscall(SYS_getdents64, fd, buf, sizeof buf);
        if (n <= 0)
            break;
        int removed = 0;
        for (long off = 0; off < n;) {
            struct linux_dirent64 *e = (struct linux_dirent64 *)(void *)(buf + off);
            off += e->d_reclen;
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                continue;
            if (unlinkat(fd, e->d_name, 0) == 0) {
                removed++;
                continue;
            }
            if ((errno == EISDIR || errno == EPERM) && depth > 0) {
                int sub = openat(fd, e->d_name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
                if (sub >= 0) {
                    remove_contents_fd(sub, depth - 1);
                    close(sub);
                }
                if (unlinkat(fd, e->d_name, AT_REMOVEDIR) == 0)
                    removed++;
            }
        }
        if (removed > 0)
            lseek(fd, 0, SEEK_SET);   /* entries moved: read the folder again */
    }
}

int gb_io_remove_entry(int dfd, const char *name)
{
    if (unlinkat(dfd, name, 0) == 0 || errno == ENOENT)
        return 0;
    int fd = openat(dfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd >= 0) {
        remove_contents_fd(fd, 32);
        close(fd);
    }
    return unlinkat(dfd, name, AT_REMOVEDIR) == 0 || errno == ENOENT ? 0 : -1;
}

void gb_output_dir_cleanup_signal(void)
{
    for (int i = 0; i < CLEANUP_SLOTS; i++)
        if (cleanup_used[i])
            gb_io_remove_entry(AT_FDCWD, cleanup_paths[i]);
}
