/* The MPI distributor (gb_mpi.h, docs/mpi.md): the slots of gearbench/distribute.h as
 * one contiguous MPI type each, gathered with MPI_Allgatherv in place; the end of a run
 * as a non-blocking barrier that a failed rank does not wait on for ever. */
#include "gb_mpi.h"

#include "gearbench/error.h"

#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct mpi_ctx {
    MPI_Comm comm;   /* the work's collectives */
    MPI_Comm end;    /* the end's barrier alone: a rank that left the work early must not
                        match its barrier against the others' gathers */
} mpi_ctx;

static mpi_ctx ctx;
static gb_distributor dist;

/* MPI_Wait without its busy poll: a rank that finished its block first sleeps (0.5 ms
 * at a time, nothing next to a simulation) instead of taking a core from the ranks still
 * computing, which matters when ranks share cores (docs/mpi.md, "How it scales"). */
static int wait_sleeping(MPI_Request *req)
{
    const struct timespec nap = { 0, 500 * 1000 };
    for (;;) {
        int flag = 0;
        int err = MPI_Test(req, &flag, MPI_STATUS_IGNORE);
        if (err != MPI_SUCCESS || flag)
            return err;
        nanosleep(&nap, NULL);
    }
}

static int mpi_allgather(void *user, void *buf, size_t slot_bytes, const size_t *counts)
{
    mpi_ctx *c = user;
    int size = 0;
    MPI_Comm_size(c->comm, &size);
    int *rc = malloc((size_t)size * sizeof *rc), *displ = malloc((size_t)size * sizeof *displ);
    if (rc == NULL || displ == NULL) {
        free(rc);
        free(displ);
        dist.abort(user, gb_exit_code(GB_ENOMEM));   /* the others wait in the gather */
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    size_t at = 0;
    for (int r = 0; r < size; r++) {
        /* the same counts on every rank: a refusal here is every rank's */
        if (counts[r] > (size_t)INT_MAX || at > (size_t)INT_MAX - counts[r] || slot_bytes > (size_t)INT_MAX) {
            free(rc);
            free(displ);
            return gb_error_set(GB_EINVAL, "MPI: %zu slots of %zu bytes are too many for one gather",
                                at + counts[r], slot_bytes);
        }
        rc[r] = (int)counts[r];
        displ[r] = (int)at;
        at += counts[r];
    }
    int err = MPI_SUCCESS;
    if (at > 0 && slot_bytes > 0) {
        MPI_Datatype slot;
        err = MPI_Type_contiguous((int)slot_bytes, MPI_BYTE, &slot);
        if (err == MPI_SUCCESS)
            err = MPI_Type_commit(&slot);
        if (err == MPI_SUCCESS) {
            MPI_Request req;
            err = MPI_Iallgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, buf, rc, displ, slot, c->comm,
                                  &req);
            if (err == MPI_SUCCESS)
                err = wait_sleeping(&req);
            MPI_Type_free(&slot);
        }
    }
    free(rc);
    free(displ);
    if (err != MPI_SUCCESS) {
        char msg[MPI_MAX_ERROR_STRING];
        int len = 0;
        MPI_Error_string(err, msg, &len);
        return gb_error_set(GB_EIO, "MPI: the gather failed: %s", msg);
    }
    return GB_OK;
}

static void mpi_abort(void *user, int code)
{
    mpi_ctx *c = user;
    fflush(stdout);
    fflush(stderr);
    MPI_Abort(c->comm, code);
    exit(code);   /* MPI_Abort does not return */
}

const gb_distributor *gb_mpi_begin(int *argc, char ***argv)
{
    int provided = 0;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        gb_error_set(GB_ECONFIG, "MPI: MPI_Init_thread failed");
        return NULL;
    }
    if (provided < MPI_THREAD_FUNNELED) {
        gb_error_set(GB_ECONFIG, "MPI: the library gives thread level %d, below "
                     "MPI_THREAD_FUNNELED (OpenMP threads run inside each rank)", provided);
        MPI_Finalize();
        return NULL;
    }
    MPI_Comm_dup(MPI_COMM_WORLD, &ctx.comm);
    MPI_Comm_dup(MPI_COMM_WORLD, &ctx.end);
    /* errors come back as codes (mpi_allgather's message), not as MPI's own abort */
    MPI_Comm_set_errhandler(ctx.comm, MPI_ERRORS_RETURN);
    MPI_Comm_rank(ctx.comm, &dist.rank);
    MPI_Comm_size(ctx.comm, &dist.size);
    dist.ctx = &ctx;
    dist.allgather = mpi_allgather;
    dist.abort = mpi_abort;
    return &dist;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int gb_mpi_end(const gb_distributor *d, int rc, double timeout_s, void (*on_timeout)(void *),
               void *user)
{
    mpi_ctx *c = d->ctx;
    MPI_Request req;
    MPI_Ibarrier(c->end, &req);
    const double t0 = now();
    const struct timespec nap = { 0, 10 * 1000 * 1000 };
    for (;;) {
        int flag = 0;
        MPI_Test(&req, &flag, MPI_STATUS_IGNORE);
        if (flag)
            break;
        if (rc != 0 && now() - t0 > timeout_s) {
            if (on_timeout != NULL)
                on_timeout(user);
            mpi_abort(c, rc);
        }
        nanosleep(&nap, NULL);
    }
    MPI_Comm_free(&c->comm);
    MPI_Comm_free(&c->end);
    MPI_Finalize();
    return rc;
}
