/* src/common/threads.h — how many threads the library's inner loops may use (not
 * public). The chain's and the order map's callers give a thread count (jobs, -j); the
 * steps that run before the channels are shared out (inflating the tach's chunks,
 * refining its edges) take it from here, so that one job means one thread throughout.
 * Results never depend on it (each such loop computes the same bits on any count). */
#ifndef GB_COMMON_THREADS_H
#define GB_COMMON_THREADS_H

/* The calling thread's count for the loops below it: n >= 1, or 0 (the default: one
 * per core). Returns the previous value, to put back. Thread-local. */
int gb_threads_set(int n);

/* The threads an inner parallel loop may use now: 1 inside a parallel region (the
 * caller's threads are already busy), else the count set (0: omp_get_num_procs()). */
int gb_threads(void);

#endif
