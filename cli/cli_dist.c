/* The ranks of `gearbench sweep` and `gearbench fit` (cli_dist.h, docs/mpi.md). */
#include "cli_dist.h"
#include "cli.h"

#include "gearbench/error.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#ifdef GB_HAVE_MPI
#include "mpi/gb_mpi.h"
#endif

/* The ranks an MPI launcher started this process among: Open MPI's mpirun, MPICH's
 * hydra and Slurm's srun --mpi=pmi2 say so in the environment; 0 when none did. */
static long launched_size(void)
{
    static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"};
    for (size_t i = 0; i < sizeof vars / sizeof vars[0]; i++) {
        const char *v = getenv(vars[i]);
        if (v != NULL && *v != '\0')
            return strtol(v, NULL, 10);
    }
    return getenv("PMIX_RANK") != NULL ? 1 : 0;   /* srun --mpi=pmix: the size from MPI */
}

#ifndef GB_HAVE_MPI
static int launched_rank(void)
{
    static const char *const vars[] = {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"};
    for (size_t i = 0; i < sizeof vars / sizeof vars[0]; i++) {
        const char *v = getenv(vars[i]);
        if (v != NULL && *v != '\0')
            return (int)strtol(v, NULL, 10);
    }
    return 0;
}
#endif

#ifdef GB_HAVE_MPI
static int saved_stderr = -1;   /* a rank > 0's own stderr, while fd 2 is captured */

/* A rank > 0 prints nothing: stdout to /dev/null, stderr into memory (shown only when it
 * fails alone, cli_dist_end). */
static void silence(void)
{
    fflush(stdout);
    fflush(stderr);
    int null = open("/dev/null", O_WRONLY);
    if (null >= 0) {
        dup2(null, STDOUT_FILENO);
        close(null);
    }
    int mem = memfd_create("gearbench-stderr", 0);
    if (mem >= 0 && (saved_stderr = dup(STDERR_FILENO)) >= 0) {
        dup2(mem, STDERR_FILENO);
        close(mem);
    } else if (mem >= 0) {
        close(mem);
    }
}

/* A rank > 0 that failed alone: what it said, to its own stderr, each line "rank R: " */
static void show_captured(void *user)
{
    const gb_distributor *d = user;
    if (saved_stderr < 0)
        return;
    fflush(stderr);
    off_t n = lseek(STDERR_FILENO, 0, SEEK_END);
    FILE *out = fdopen(saved_stderr, "w");
    if (out == NULL)
        return;
    fprintf(out, "gearbench: rank %d of %d failed while the others wait for it:\n", d->rank, d->size);
    if (n > 0) {
        char *buf = malloc((size_t)n + 1);
        if (buf != NULL && pread(STDERR_FILENO, buf, (size_t)n, 0) == (ssize_t)n) {
            buf[n] = '\0';
            for (char *line = strtok(buf, "\n\r"); line != NULL; line = strtok(NULL, "\n\r"))
                fprintf(out, "  rank %d: %s\n", d->rank, line);
        }
        free(buf);
    }
    fflush(out);
}
#endif

int cli_dist_begin(const char *cmd, const gb_distributor **d)
{
    *d = gb_distributor_serial();
    long size = launched_size();
#ifdef GB_HAVE_MPI
    if (size == 0)
        return 0;   /* not under a launcher: no MPI at all */
    const gb_distributor *m = gb_mpi_begin(NULL, NULL);
    if (m == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    *d = m;
    if (m->rank > 0)
        silence();
    return 0;
#else
    if (size > 1) {
        if (launched_rank() == 0)
            return cli_usage(cmd, "started as %ld ranks by an MPI launcher, but this gearbench is "
                             "built without MPI (no libopenmpi-dev, or -DGB_MPI=OFF, when it was "
                             "configured): every rank would run the whole job. Install "
                             "libopenmpi-dev and rebuild (docs/mpi.md), or split the work with "
                             "--shard I/N", size);
        return 64;
    }
    return 0;
#endif
}

int cli_dist_end(const gb_distributor *d, int rc)
{
#ifdef GB_HAVE_MPI
    if (d != NULL && d != gb_distributor_serial()) {
        fflush(stdout);
        fflush(stderr);
        return gb_mpi_end(d, rc, 10.0, show_captured, (void *)d);
    }
#endif
    return rc;
}
