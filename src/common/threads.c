/* The calling thread's budget for the library's inner parallel loops, and the loop
 * itself (threads.h). */
#include "threads.h"

#include <omp.h>
#include <pthread.h>
#include <stdatomic.h>

static _Thread_local int budget;
static _Thread_local int inside;   /* a gb_parallel_for worker, or its caller inside it */

int gb_threads_set(int n)
{
    const int old = budget;
    budget = n > 0 ? n : 0;
    return old;
}

int gb_threads(void)
{
    if (inside || omp_in_parallel())
        return 1;
    const int n = budget > 0 ? budget : omp_get_num_procs();
    return n > 0 ? n : 1;
}

enum { MAX_THREADS = 64 };

typedef struct loop {
    size_t n;
    atomic_size_t next;
    void (*fn)(void *ctx, size_t i, int t);
    void *ctx;
} loop;

typedef struct worker {
    loop *l;
    int t;
} worker;

static void run_share(loop *l, int t)
{
    for (;;) {
        const size_t i = atomic_fetch_add_explicit(&l->next, 1, memory_order_relaxed);
        if (i >= l->n)
            break;
        l->fn(l->ctx, i, t);
    }
}

static void *worker_main(void *arg)
{
    worker *w = arg;
    inside = 1;
    run_share(w->l, w->t);
    return NULL;
}

void gb_parallel_for(size_t n, int nt, void (*fn)(void *ctx, size_t i, int t), void *ctx)
{
    if (nt > MAX_THREADS)
        nt = MAX_THREADS;
    if ((size_t)nt > n)
        nt = (int)n;
    if (nt <= 1) {
        for (size_t i = 0; i < n; i++)
            fn(ctx, i, 0);
        return;
    }
    loop l = { .n = n, .fn = fn, .ctx = ctx };
    atomic_init(&l.next, 0);
    pthread_t th[MAX_THREADS];
    worker w[MAX_THREADS];
    int started[MAX_THREADS] = { 0 };
    for (int t = 1; t < nt; t++) {
        w[t] = (worker){ &l, t };
        started[t] = pthread_create(&th[t], NULL, worker_main, &w[t]) == 0;
    }
    const int was = inside;
    inside = 1;
    run_share(&l, 0);
    inside = was;
    for (int t = 1; t < nt; t++)
        if (started[t])
            pthread_join(th[t], NULL);
}
