/* src/common/trace.h — marks on the calling thread's path through a long call, for the
 * benchmarks that time its steps (bench_chain --trace; not public). A mark calls the
 * hook the same thread set, with the step just finished; on any other thread, or with
 * no hook, it does nothing (one thread-local load). The library never prints: what a
 * mark means (a clock read) is the hook's. */
#ifndef GB_COMMON_TRACE_H
#define GB_COMMON_TRACE_H

typedef void (*gb_trace_fn)(void *ctx, const char *step);

/* The calling thread's hook (NULL: none); returns the previous one. Thread-local. */
gb_trace_fn gb_trace_set(gb_trace_fn fn, void *ctx);

/* `step` (a string literal: kept by the hook as it is) has just ended on this thread. */
void gb_trace_mark(const char *step);

#endif
