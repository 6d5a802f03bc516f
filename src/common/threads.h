/* src/common/threads.h — how many threads the library's inner loops may use, and a
 * loop over them (not public). The chain's and the order map's callers give a thread
 * count (jobs, -j); the steps that run before the channels are shared out (inflating
 * the tach's chunks, timing its edges, the map's grid) take it from here, so that one
 * job means one thread throughout. Results never depend on it: each such loop computes
 * every item on its own, the same bits on any count. */
#ifndef GB_COMMON_THREADS_H
#define GB_COMMON_THREADS_H

#include <stddef.h>

/* The calling thread's count for the loops below it: n >= 1, or 0 (the default: one
 * per core). Returns the previous value, to put back. Thread-local. */
int gb_threads_set(int n);

/* The threads an inner loop may use now: 1 inside an OpenMP parallel region or a
 * gb_parallel_for (the caller's threads are busy already), else the count set (0: one
 * per core). */
int gb_threads(void);

/* fn(ctx, i, t) for every i in [0, n), each once, in no given order, on up to `nt`
 * threads (the caller's among them; t in [0, nt) names the thread, for its own
 * buffers); returns when every i is done. Threads are started for the loop and joined
 * after it (plain pthreads: nothing spins between loops, unlike an OpenMP team); one
 * that cannot start leaves its share to the others. nt <= 1 or n <= 1: in order, on
 * the caller, t = 0. */
void gb_parallel_for(size_t n, int nt, void (*fn)(void *ctx, size_t i, int t), void *ctx);

#endif
