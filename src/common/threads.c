/* The calling thread's budget for the library's inner parallel loops (threads.h). */
#include "threads.h"

#include <omp.h>

static _Thread_local int budget;

int gb_threads_set(int n)
{
    const int old = budget;
    budget = n > 0 ? n : 0;
    return old;
}

int gb_threads(void)
{
    if (omp_in_parallel())
        return 1;
    const int n = budget > 0 ? budget : omp_get_num_procs();
    return n > 0 ? n : 1;
}
