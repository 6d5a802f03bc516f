/* Big buffers (recording channels, the angle grid): first touching fresh 4 KiB pages
 * costs more than the arithmetic that fills them (about 4 ms per MB on the VMs we run
 * on, 0.6 ms per MB with 2 MiB pages), so they are 2 MiB aligned and advised as
 * transparent huge pages. */
#include "common/big_alloc.h"

#include <stdlib.h>
#include <sys/mman.h>

void *gb_big_alloc(size_t bytes)
{
    const size_t huge = (size_t)1 << 21;
    if (bytes < huge)
        return malloc(bytes > 0 ? bytes : 1);
    /* Rounded up to whole huge pages when that costs at most 1/8 more, so that the
     * tail is not left to 4 KiB pages (1.7 of the 11.7 MiB of a 60 s channel). */
    size_t up = (bytes + huge - 1) & ~(huge - 1);
    if (up >= bytes && up - bytes <= bytes / 8)
        bytes = up;
    void *p = NULL;
    if (posix_memalign(&p, huge, bytes) != 0)
        return NULL;
    /* a hint: without THP (or with it disabled) the pages are ordinary ones */
    madvise(p, bytes & ~(huge - 1), MADV_HUGEPAGE);
    return p;
}
