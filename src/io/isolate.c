/* A driver's open checked first in a child process (see isolate.h). The child is a
 * server, forked once per process (at its first isolated open) and asked about every
 * file after that over a socket: forking a process that holds gigabytes copies its
 * page tables (55 ms per open measured in bench_chain), a request costs a round trip.
 * Measured on a shipped recording, 200 bit flips in the global heap that holds its
 * strings: 50 segfaults, 1 abort and 2 hangs of HDF5 in the process before; none now. */
#include "isolate.h"
#include "recording_internal.h"
#include "gearbench/error.h"
#include "common/trace.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

enum { CHILD_SECONDS = 30 };
#define CHILD_EXTRA_BYTES ((rlim_t)1 << 30)   /* address space beyond the parent's */

#if defined(__SANITIZE_ADDRESS__)
#define GB_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GB_ASAN 1
#endif
#endif

/* In the child: open as the process would, read the metadata, touch what the driver's
 * check names; GB_OK or the failure (gb_error_*). */
static int child_open(const gb_io_driver *d, const char *path, off_t size, const gb_read_options *opt)
{
    gb_io_reader *r = d->open(path, size, opt);
    if (r == NULL)
        return gb_error_code();
    int rc = GB_OK;
    if (r->ops->meta != NULL) {
        gb_recording *meta = gb_recording_create();
        rc = meta != NULL ? r->ops->meta(r, meta) : gb_error_set(GB_ENOMEM, "out of memory");
        gb_recording_destroy(meta);
    }
    if (rc == GB_OK && r->ops->check != NULL)
        rc = r->ops->check(r);
    gb_io_close(r);
    return rc;
}

static void child_limits(void)
{
    /* a crash must end the child: no handler of the parent's (a test framework's,
     * a sanitizer's) may catch it and carry on in the copy */
    static const int fatal[] = { SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGALRM, SIGXCPU };
    for (size_t i = 0; i < sizeof fatal / sizeof *fatal; i++)
        signal(fatal[i], SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
#ifndef GB_ASAN
    /* ASan reserves terabytes of shadow memory: no address-space limit under it */
    FILE *fp = fopen("/proc/self/statm", "r");
    unsigned long pages = 0;
    if (fp != NULL) {
        if (fscanf(fp, "%lu", &pages) != 1)
            pages = 0;
        fclose(fp);
    }
    if (pages > 0) {
        struct rlimit as = { (rlim_t)pages * (rlim_t)sysconf(_SC_PAGESIZE) + CHILD_EXTRA_BYTES, RLIM_INFINITY };
        as.rlim_max = as.rlim_cur;
        setrlimit(RLIMIT_AS, &as);
    }
#endif
}

/* The child is a server, forked once (while the process is small, at its first HDF5
 * file) and asked about every file after that over a socket: forking a process that
 * holds gigabytes copies its page tables (55 ms per open measured in bench_chain),
 * a request costs a round trip. A server that crashed or overran answers nothing: the
 * file is asked once more of a new server (a server may have been killed for another
 * reason), and refused when that one dies too. Requests are serialised (one mutex);
 * the server ends when the process does (the socket's last end closes). A request:
 * format (a byte), the rate_hz option (a double), the path, then the selected
 * channel names, NUL-separated; an answer: "CODE MESSAGE". */
enum { REQUEST_MAX = 65536 };

static pthread_mutex_t probe_mutex = PTHREAD_MUTEX_INITIALIZER;

static int probe_sock = -1;
static pid_t probe_pid = -1, probe_owner = -1;

static void serve(int sock)
{
    static char req[REQUEST_MAX];
    for (;;) {
        ssize_t n = recv(sock, req, sizeof req - 1, 0);
        if (n <= 0)
            _exit(0);   /* the process has gone */
        req[n] = '\0';
        if (n < 1 + (ssize_t)sizeof(double) + 1)
            _exit(1);
        const gb_io_driver *d = gb_io_driver_of((gb_format)(unsigned char)req[0]);
        double rate = 0.0;
        memcpy(&rate, req + 1, sizeof rate);
        const char *path = req + 1 + sizeof rate;
        const char *names[4096];
        size_t count = 0;
        for (const char *p = path + strlen(path) + 1; p < req + n && count < 4096; p += strlen(p) + 1)
            names[count++] = p;
        gb_read_options opt = { .channels = count ? names : NULL, .n_channels = count, .rate_hz = rate };
        struct stat st;
        int rc;
        alarm(CHILD_SECONDS);
        if (d == NULL)
            rc = gb_error_set(GB_EINVAL, "no driver for format %d", (int)(unsigned char)req[0]);
        else if (stat(path, &st) != 0)
            rc = gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
        else
            rc = child_open(d, path, st.st_size, &opt);
        alarm(0);
        char msg[1024 + 16];
        int len = snprintf(msg, sizeof msg, "%d %s", rc, rc == GB_OK ? "" : gb_error_message());
        if (send(sock, msg, (size_t)(len < (int)sizeof msg ? len : (int)sizeof msg - 1), MSG_NOSIGNAL) < 0)
            _exit(0);
    }
}

static int start_server(const char *path)
{
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0)
        return gb_error_set(GB_EIO, "cannot check '%s': %s", path, strerror(errno));
    const pid_t parent = getpid();
    gb_io_hdf5_lock();
    pid_t pid = fork();
    if (pid == 0) {
        gb_io_set_isolated_child();
        /* the child: this thread's copy owns the lock; HDF5's state is idle */
        gb_io_hdf5_unlock();
        int devnull = open("/dev/null", O_RDWR);
        if (devnull >= 0) {
            dup2(devnull, STDIN_FILENO);
            dup2(devnull, STDOUT_FILENO);
            dup2(devnull, STDERR_FILENO);
        }
        /* keep no other descriptor of the process's open: a pipe held here would
         * keep its reader waiting */
        if (dup2(sv[1], 3) < 0)
            _exit(1);
        close_range(4, ~0u, 0);
        child_limits();
        serve(3);
    }
    gb_io_hdf5_unlock();
    close(sv[1]);
    if (pid < 0) {
        close(sv[0]);
        return gb_error_set(GB_EIO, "cannot check '%s': fork failed: %s", path, strerror(errno));
    }
    probe_sock = sv[0];
    probe_pid = pid;
    probe_owner = parent;
    return GB_OK;
}

/* The server is gone (crashed, overran, or not answering as it should): reap it and
 * say why. */
static int server_died(const gb_io_driver *d, const char *path)
{
    const char *lib = d->format == GB_FORMAT_HDF5 ? "HDF5" : d->what;
    int status = 0;
    close(probe_sock);
    while (waitpid(probe_pid, &status, 0) < 0 && errno == EINTR)
        ;
    probe_sock = -1;
    probe_pid = -1;
    if (WIFSIGNALED(status) && (WTERMSIG(status) == SIGALRM || WTERMSIG(status) == SIGXCPU))
        return gb_error_set(GB_EDATA, "%s could not read '%s': it is corrupt (reading its "
                            "metadata ran over %d s)", lib, path, (int)CHILD_SECONDS);
    if (WIFSIGNALED(status))
        return gb_error_set(GB_EDATA, "%s could not read '%s': it is corrupt (the library "
                            "crashed on its metadata: signal %d)", lib, path, WTERMSIG(status));
    return gb_error_set(GB_EDATA, "%s could not read '%s': it is corrupt (reading its metadata "
                        "failed, exit %d)", lib, path, WIFEXITED(status) ? WEXITSTATUS(status) : -1);
}

int gb_io_isolated_open(const gb_io_driver *d, const char *path, const gb_read_options *opt)
{
    static char req[REQUEST_MAX];
    pthread_mutex_lock(&probe_mutex);
    const double rate = opt != NULL ? opt->rate_hz : 0.0;
    const size_t head = 1 + sizeof rate;
    size_t n = head + strlen(path) + 1;
    int rc = n < sizeof req ? GB_OK : gb_error_set(GB_EINVAL, "path too long: '%.64s...'", path);
    if (rc == GB_OK) {
        req[0] = (char)d->format;
        memcpy(req + 1, &rate, sizeof rate);
        memcpy(req + head, path, n - head);
    }
    for (size_t i = 0; rc == GB_OK && opt != NULL && opt->channels != NULL && i < opt->n_channels; i++) {
        size_t m = strlen(opt->channels[i]) + 1;
        if (n + m > sizeof req || i >= 4096)
            rc = gb_error_set(GB_EINVAL, "'%s': too many or too long channel names to check", path);
        else
            memcpy(req + n, opt->channels[i], m);
        n += m;
    }
    if (rc == GB_OK && probe_sock >= 0 && probe_owner != getpid()) {
        close(probe_sock);   /* a forked copy of the process: its own server */
        probe_sock = -1;
    }
    for (int attempt = 0; rc == GB_OK && attempt < 2; attempt++) {
        if (probe_sock < 0 && (rc = start_server(path)) != GB_OK)
            break;
        char msg[1024 + 16];
        ssize_t got = send(probe_sock, req, n, MSG_NOSIGNAL) == (ssize_t)n ? 0 : -1;
        while (got == 0 && (got = recv(probe_sock, msg, sizeof msg - 1, 0)) < 0 && errno == EINTR)
            got = 0;
        int code = 0, at = 0;
        if (got > 0) {
            msg[got] = '\0';
            if (sscanf(msg, "%d %n", &code, &at) == 1) {
                rc = code == GB_OK ? GB_OK : gb_error_set(code, "%s", msg + at);
                break;
            }
        }
        rc = server_died(d, path);
        if (attempt == 0)
            rc = GB_OK;   /* once more, with a new server */
    }
    pthread_mutex_unlock(&probe_mutex);
    gb_trace_mark("isolated check");
    return rc;
}

