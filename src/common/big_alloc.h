/* src/common/big_alloc.h — big buffers of the library (not public): recording channels,
 * the angle grid. */
#ifndef GB_COMMON_BIG_ALLOC_H
#define GB_COMMON_BIG_ALLOC_H

#include <stddef.h>

/* malloc for big buffers: released by free() (and grown by realloc), NULL when out of
 * memory. From 2 MiB up the block is 2 MiB aligned and advised as transparent huge
 * pages, which makes first touching it several times cheaper (about 4 ms per MB with
 * 4 KiB pages on the VMs we run on, 0.6 ms with 2 MiB ones). Thread-safe. */
void *gb_big_alloc(size_t bytes);

#endif
