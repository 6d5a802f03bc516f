/* The calling thread's trace hook (trace.h). */
#include "trace.h"

#include <stddef.h>

static _Thread_local gb_trace_fn hook;
static _Thread_local void *hook_ctx;

gb_trace_fn gb_trace_set(gb_trace_fn fn, void *ctx)
{
    const gb_trace_fn old = hook;
    hook = fn;
    hook_ctx = ctx;
    return old;
}

void gb_trace_mark(const char *step)
{
    if (hook != NULL)
        hook(hook_ctx, step);
}
