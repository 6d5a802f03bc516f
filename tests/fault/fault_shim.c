/* Fault injection for the robustness tier (docs/robustness.md, "Outputs and faults"):
 * an LD_PRELOAD library, built for the tests only, that makes the K-th call of one
 * class of operations fail, as a full or failing disk, a lost NFS server or an
 * exhausted memory would.
 *
 *   GB_FAULT_OP     write | fsync | rename | mkdir | open | malloc   (which class)
 *   GB_FAULT_K      the call to fail, 1-based (0 or unset: none, only count)
 *   GB_FAULT_ERRNO  EIO (default) | ENOSPC | ENOMEM | EROFS
 *   GB_FAULT_STICKY 1: every call from the K-th on fails (a disk that stays full)
 *   GB_FAULT_COUNTS a file: at exit, "op count" lines of every class (to find N)
 *   GB_FAULT_SLEEP_US  sleep so long in every rename (slow renames, as on NFS)
 *   GB_FAULT_BACKTRACE 1: on SIGSEGV/SIGABRT print the stack to stderr, then die of it
 *
 * The classes: write = write, pwrite, pwrite64, writev, and stdio's flushes (fflush,
 * fclose of a stream open for writing): glibc's stdio writes through internal calls an
 * LD_PRELOAD library cannot see, so its failures are injected where glibc reports them
 * (the flush returns EOF with errno set and the stream's error flag raised; fclose still
 * closes). fsync = fsync, fdatasync. rename = rename, renameat, renameat2. mkdir =
 * mkdir, mkdirat, mkdtemp. open = open/openat/creat/fopen (only for writing: O_WRONLY,
 * O_RDWR, O_CREAT, or a mode other than "r"), mkstemp, mkostemp. malloc = malloc, calloc,
 * realloc, strdup, strndup called from the gearbench executable itself (the return
 * address lies in its text): an allocation inside HDF5, FFTW or jansson is not failed,
 * because those libraries do not all survive it (docs/robustness.md says which);
 * GB_FAULT_MALLOC_ALL=1 counts and fails every caller's allocations (for that study).
 *
 * Faults are injected in the main process only: a forked child (the HDF5 isolation
 * server) neither counts nor fails. */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <dlfcn.h>
#include <execinfo.h>
#include <signal.h>
#include <errno.h>
#include <fcntl.h>
#include <link.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <pthread.h>
#include <unistd.h>

enum { OP_WRITE, OP_FSYNC, OP_RENAME, OP_MKDIR, OP_OPEN, OP_MALLOC, OP_COUNT };
static const char *const op_names[OP_COUNT] = {"write", "fsync", "rename", "mkdir", "open", "malloc"};

static int ready;              /* set by the constructor */
static int in_child;           /* after fork: no faults, no counting */
static int target_op = -1;
static long target_k;
static int sticky;
static int fault_errno = EIO;
static long sleep_us;
static const char *counts_path;
static long counts[OP_COUNT];
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static uintptr_t exe_lo, exe_hi;   /* the executable's text */
static int malloc_all;

static void on_fork_child(void) { in_child = 1; }

static int find_exe(struct dl_phdr_info *info, size_t size, void *data)
{
    (void)size; (void)data;
    /* the first object is the program itself */
    for (int i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        if (ph->p_type == PT_LOAD && (ph->p_flags & PF_X)) {
            uintptr_t lo = info->dlpi_addr + ph->p_vaddr, hi = lo + ph->p_memsz;
            if (exe_lo == 0 || lo < exe_lo) exe_lo = lo;
            if (hi > exe_hi) exe_hi = hi;
        }
    }
    return 1;
}

static void on_crash(int sig)
{
    void *frames[64];
    int n = backtrace(frames, 64);
    backtrace_symbols_fd(frames, n, 2);
    signal(sig, SIG_DFL);
    raise(sig);
}

__attribute__((constructor)) static void fault_init(void)
{
    const char *bt = getenv("GB_FAULT_BACKTRACE");
    if (bt != NULL && bt[0] == '1') {
        signal(SIGSEGV, on_crash);
        signal(SIGABRT, on_crash);
    }
    const char *op = getenv("GB_FAULT_OP"), *k = getenv("GB_FAULT_K"), *e = getenv("GB_FAULT_ERRNO");
    const char *s = getenv("GB_FAULT_STICKY"), *sl = getenv("GB_FAULT_SLEEP_US");
    for (int i = 0; op != NULL && i < OP_COUNT; i++)
        if (strcmp(op, op_names[i]) == 0)
            target_op = i;
    target_k = k ? atol(k) : 0;
    sticky = s != NULL && s[0] == '1';
    if (e != NULL)
        fault_errno = strcmp(e, "ENOSPC") == 0 ? ENOSPC : strcmp(e, "ENOMEM") == 0 ? ENOMEM
                      : strcmp(e, "EROFS") == 0 ? EROFS : EIO;
    sleep_us = sl ? atol(sl) : 0;
    counts_path = getenv("GB_FAULT_COUNTS");
    malloc_all = getenv("GB_FAULT_MALLOC_ALL") != NULL && getenv("GB_FAULT_MALLOC_ALL")[0] == '1';
    dl_iterate_phdr(find_exe, NULL);
    pthread_atfork(NULL, NULL, on_fork_child);
    ready = 1;
}

__attribute__((destructor)) static void fault_fini(void)
{
    if (!ready || in_child || counts_path == NULL)
        return;
    ready = 0;
    int fd = open(counts_path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        return;
    char line[64];
    for (int i = 0; i < OP_COUNT; i++) {
        int n = snprintf(line, sizeof line, "%s %ld\n", op_names[i], counts[i]);
        if (write(fd, line, (size_t)n) < 0)
            break;
    }
    close(fd);
}

/* Count a call of class `op`; 1 when it is to fail (errno is then set). */
static int should_fail(int op)
{
    if (!ready || in_child)
        return 0;
    pthread_mutex_lock(&lock);
    long n = ++counts[op];
    pthread_mutex_unlock(&lock);
    if (op != target_op || target_k <= 0)
        return 0;
    if (n == target_k || (sticky && n > target_k)) {
        errno = op == OP_MALLOC ? ENOMEM : fault_errno;
        return 1;
    }
    return 0;
}

#define REAL(ret, name, ...)                                                     \
    static ret (*real_##name)(__VA_ARGS__);                                      \
    if (real_##name == NULL)                                                     \
        real_##name = (ret (*)(__VA_ARGS__))dlsym(RTLD_NEXT, #name)

/* ---- write ------------------------------------------------------------------------ */
ssize_t write(int fd, const void *buf, size_t n)
{
    REAL(ssize_t, write, int, const void *, size_t);
    if (fd > 2 && should_fail(OP_WRITE))
        return -1;
    return real_write(fd, buf, n);
}

ssize_t pwrite(int fd, const void *buf, size_t n, off_t off)
{
    REAL(ssize_t, pwrite, int, const void *, size_t, off_t);
    if (should_fail(OP_WRITE))
        return -1;
    return real_pwrite(fd, buf, n, off);
}

ssize_t pwrite64(int fd, const void *buf, size_t n, off64_t off)
{
    REAL(ssize_t, pwrite64, int, const void *, size_t, off64_t);
    if (should_fail(OP_WRITE))
        return -1;
    return real_pwrite64(fd, buf, n, off);
}

ssize_t writev(int fd, const struct iovec *iov, int cnt)
{
    REAL(ssize_t, writev, int, const struct iovec *, int);
    if (fd > 2 && should_fail(OP_WRITE))
        return -1;
    return real_writev(fd, iov, cnt);
}

static int writing_stream(FILE *fp)
{
    return fp != NULL && fp != stdout && fp != stderr && (fp->_flags & 0x0008 /* _IO_NO_WRITES */) == 0;
}

int fflush(FILE *fp)
{
    REAL(int, fflush, FILE *);
    if (writing_stream(fp) && should_fail(OP_WRITE)) {
        int e = errno;
        fp->_flags |= 0x0020;   /* _IO_ERR_SEEN: ferror() is true, as after a failed write */
        errno = e;
        return EOF;
    }
    return real_fflush(fp);
}

int fclose(FILE *fp)
{
    REAL(int, fclose, FILE *);
    if (writing_stream(fp) && should_fail(OP_WRITE)) {
        int e = errno;
        real_fclose(fp);
        errno = e;
        return EOF;
    }
    return real_fclose(fp);
}

/* ---- fsync ------------------------------------------------------------------------ */
int fsync(int fd)
{
    REAL(int, fsync, int);
    if (should_fail(OP_FSYNC))
        return -1;
    return real_fsync(fd);
}

int fdatasync(int fd)
{
    REAL(int, fdatasync, int);
    if (should_fail(OP_FSYNC))
        return -1;
    return real_fdatasync(fd);
}

/* ---- rename ----------------------------------------------------------------------- */
static void slow(void)
{
    if (sleep_us > 0 && ready && !in_child)
        usleep((useconds_t)sleep_us);
}

int rename(const char *a, const char *b)
{
    REAL(int, rename, const char *, const char *);
    slow();
    if (should_fail(OP_RENAME))
        return -1;
    return real_rename(a, b);
}

int renameat(int da, const char *a, int db, const char *b)
{
    REAL(int, renameat, int, const char *, int, const char *);
    slow();
    if (should_fail(OP_RENAME))
        return -1;
    return real_renameat(da, a, db, b);
}

int renameat2(int da, const char *a, int db, const char *b, unsigned flags)
{
    REAL(int, renameat2, int, const char *, int, const char *, unsigned);
    slow();
    if (should_fail(OP_RENAME))
        return -1;
    return real_renameat2(da, a, db, b, flags);
}

/* ---- mkdir ------------------------------------------------------------------------ */
int mkdir(const char *p, mode_t m)
{
    REAL(int, mkdir, const char *, mode_t);
    if (should_fail(OP_MKDIR))
        return -1;
    return real_mkdir(p, m);
}

int mkdirat(int d, const char *p, mode_t m)
{
    REAL(int, mkdirat, int, const char *, mode_t);
    if (should_fail(OP_MKDIR))
        return -1;
    return real_mkdirat(d, p, m);
}

char *mkdtemp(char *t)
{
    REAL(char *, mkdtemp, char *);
    if (should_fail(OP_MKDIR))
        return NULL;
    return real_mkdtemp(t);
}

/* ---- open for writing ------------------------------------------------------------- */
static int for_writing(int flags)
{
    return (flags & O_ACCMODE) != O_RDONLY || (flags & (O_CREAT | O_TRUNC)) != 0;
}

int open(const char *p, int flags, ...)
{
    REAL(int, open, const char *, int, ...);
    mode_t m = 0;
    if (flags & (O_CREAT | O_TMPFILE)) {
        va_list ap;
        va_start(ap, flags);
        m = (mode_t)va_arg(ap, int);
        va_end(ap);
    }
    if (for_writing(flags) && should_fail(OP_OPEN))
        return -1;
    return real_open(p, flags, m);
}

int open64(const char *p, int flags, ...)
{
    REAL(int, open64, const char *, int, ...);
    mode_t m = 0;
    if (flags & (O_CREAT | O_TMPFILE)) {
        va_list ap;
        va_start(ap, flags);
        m = (mode_t)va_arg(ap, int);
        va_end(ap);
    }
    if (for_writing(flags) && should_fail(OP_OPEN))
        return -1;
    return real_open64(p, flags, m);
}

int openat(int d, const char *p, int flags, ...)
{
    REAL(int, openat, int, const char *, int, ...);
    mode_t m = 0;
    if (flags & (O_CREAT | O_TMPFILE)) {
        va_list ap;
        va_start(ap, flags);
        m = (mode_t)va_arg(ap, int);
        va_end(ap);
    }
    if (for_writing(flags) && should_fail(OP_OPEN))
        return -1;
    return real_openat(d, p, flags, m);
}

int openat64(int d, const char *p, int flags, ...)
{
    REAL(int, openat64, int, const char *, int, ...);
    mode_t m = 0;
    if (flags & (O_CREAT | O_TMPFILE)) {
        va_list ap;
        va_start(ap, flags);
        m = (mode_t)va_arg(ap, int);
        va_end(ap);
    }
    if (for_writing(flags) && should_fail(OP_OPEN))
        return -1;
    return real_openat64(d, p, flags, m);
}

int creat(const char *p, mode_t m)
{
    REAL(int, creat, const char *, mode_t);
    if (should_fail(OP_OPEN))
        return -1;
    return real_creat(p, m);
}

FILE *fopen(const char *p, const char *mode)
{
    REAL(FILE *, fopen, const char *, const char *);
    if (mode != NULL && (mode[0] != 'r' || strchr(mode, '+') != NULL) && should_fail(OP_OPEN))
        return NULL;
    return real_fopen(p, mode);
}

FILE *fopen64(const char *p, const char *mode)
{
    REAL(FILE *, fopen64, const char *, const char *);
    if (mode != NULL && (mode[0] != 'r' || strchr(mode, '+') != NULL) && should_fail(OP_OPEN))
        return NULL;
    return real_fopen64(p, mode);
}

int mkstemp(char *t)
{
    REAL(int, mkstemp, char *);
    if (should_fail(OP_OPEN))
        return -1;
    return real_mkstemp(t);
}

int mkstemp64(char *t)
{
    REAL(int, mkstemp64, char *);
    if (should_fail(OP_OPEN))
        return -1;
    return real_mkstemp64(t);
}

int mkostemp(char *t, int flags)
{
    REAL(int, mkostemp, char *, int);
    if (should_fail(OP_OPEN))
        return -1;
    return real_mkostemp(t, flags);
}

/* ---- allocations made by gearbench's own code ----------------------------------------- */
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);

static int ours(const void *caller)
{
    uintptr_t a = (uintptr_t)caller;
    return malloc_all || (a >= exe_lo && a < exe_hi);
}

void *malloc(size_t n)
{
    if (ours(__builtin_return_address(0)) && should_fail(OP_MALLOC))
        return NULL;
    return __libc_malloc(n);
}

void *calloc(size_t m, size_t n)
{
    if (ours(__builtin_return_address(0)) && should_fail(OP_MALLOC))
        return NULL;
    return __libc_calloc(m, n);
}

void *realloc(void *p, size_t n)
{
    if (ours(__builtin_return_address(0)) && should_fail(OP_MALLOC))
        return NULL;
    return __libc_realloc(p, n);
}

char *strdup(const char *s)
{
    if (ours(__builtin_return_address(0)) && should_fail(OP_MALLOC))
        return NULL;
    size_t n = strlen(s) + 1;
    char *d = __libc_malloc(n);
    if (d != NULL)
        memcpy(d, s, n);
    return d;
}

char *strndup(const char *s, size_t max)
{
    if (ours(__builtin_return_address(0)) && should_fail(OP_MALLOC))
        return NULL;
    size_t n = strnlen(s, max);
    char *d = __libc_malloc(n + 1);
    if (d != NULL) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}
