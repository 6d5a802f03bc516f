/* gearbench/distribute.h — spreading independent work over the ranks of a cluster job
 * (docs/mpi.md). A distributor is what a sweep's point loop and a fit's evaluations
 * (gearbench/insights.h, gearbench/fit.h) are given to run their independent slots on
 * several processes: each rank computes its own block of slots (with its own OpenMP
 * threads), then one collective call hands every rank every block, in slot order. The
 * library itself holds no MPI: the default is the serial distributor (one rank, the
 * collective a no-op); the gearbench executable brings an MPI one when it is built with
 * MPI (src/mpi/). Every rank must run the same build, on the same architecture: slots
 * travel as raw bytes, and the ranks repeat the serial parts (a fit's solver steps)
 * identically from the same gathered numbers, so the result is the same bit for bit on
 * any number of ranks.
 *
 * Contract of every collective below: every rank of the distributor calls it, in the
 * same order, with the same sizes (a rank that skips one leaves the others waiting). */
#ifndef GEARBENCH_DISTRIBUTE_H
#define GEARBENCH_DISTRIBUTE_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_distributor {
    int rank;   /* 0 .. size - 1; rank 0 is the one that prints and writes */
    int size;   /* >= 1 */
    void *ctx;  /* the implementation's */
    /* buf holds sum(counts[0 .. size)) slots of slot_bytes each, rank r's block from slot
     * counts[0] + ... + counts[r - 1]; on entry a rank has filled its own block, on return
     * every rank holds every block. GB_OK, or the error (gb_error_set). */
    int (*allgather)(void *ctx, void *buf, size_t slot_bytes, const size_t *counts);
    /* End every rank's process with exit code `code`, for a failure the ranks cannot agree
     * on (one rank stopped while the others wait in a collective). Does not return. */
    void (*abort)(void *ctx, int code);
} gb_distributor;

/* One rank, size 1: the collective returns at once. Static, never NULL. */
GB_API const gb_distributor *gb_distributor_serial(void);

/* The blocks of n slots over d's ranks, in order and as even as can be (the first
 * n mod size ranks one more): counts[size] receives every rank's count, *first (may be
 * NULL) this rank's first slot. d NULL: the serial distributor. */
GB_API void gb_distributor_blocks(const gb_distributor *d, size_t n, size_t *counts, size_t *first);

/* Collective: every rank's status. GB_OK when every rank passed GB_OK; else the status of
 * the lowest failing rank, with its message (prefixed "rank R: " for R > 0) set on every
 * rank (gb_error_set). GB_ENOMEM or the collective's own failure likewise. */
GB_API int gb_distributor_agree(const gb_distributor *d, int status);

#ifdef __cplusplus
}
#endif
#endif
