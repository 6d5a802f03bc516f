/* gearbench/progress.h — the progress callback long-running library calls take. */
#ifndef GEARBENCH_PROGRESS_H
#define GEARBENCH_PROGRESS_H

#include "gearbench/api.h"
#ifdef __cplusplus
extern "C" {
#endif
/* Called with the fraction done in [0, 1]; return non-zero to cancel (the call then
 * fails with GB_ECANCELLED "cancelled"). May be NULL wherever it is accepted. */
typedef int (*gb_progress_fn)(double fraction, void *user);
#ifdef __cplusplus
}
#endif
#endif
