/* The serial distributor and the helpers every distributor shares (gearbench/distribute.h,
 * docs/mpi.md): the blocks of n slots over the ranks, and the agreement on a status. */
#include "gearbench/distribute.h"
#include "gearbench/error.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int serial_allgather(void *ctx, void *buf, size_t slot_bytes, const size_t *counts)
{
    return GB_OK;   /* one rank: its block is every block */
}

static void serial_abort(void *ctx, int code)
{
    exit(code);
}

static const gb_distributor serial = { .rank = 0, .size = 1, .ctx = NULL,
                                       .allgather = serial_allgather, .abort = serial_abort };

const gb_distributor *gb_distributor_serial(void)
{
    return &serial;
}

void gb_distributor_blocks(const gb_distributor *d, size_t n, size_t *counts, size_t *first)
{
    if (d == NULL)
        d = &serial;
    const size_t R = (size_t)d->size, q = n / R, extra = n % R;
    size_t at = 0;
    for (size_t r = 0; r < R; r++) {
        size_t c = q + (r < extra ? 1 : 0);
        if (counts != NULL)
            counts[r] = c;
        if (first != NULL && r == (size_t)d->rank)
            *first = at;
        at += c;
    }
}

typedef struct agree_slot {
    int code;
    char message[1000];
} agree_slot;

int gb_distributor_agree(const gb_distributor *d, int status)
{
    if (d == NULL || d->size <= 1)
        return status;
    const size_t R = (size_t)d->size;
    agree_slot *s = calloc(R, sizeof *s);
    size_t *counts = malloc(R * sizeof *counts);
    if (s == NULL || counts == NULL) {
        free(s);
        free(counts);
        d->abort(d->ctx, gb_exit_code(GB_ENOMEM));   /* the others wait in the collective */
        return GB_ENOMEM;
    }
    for (size_t r = 0; r < R; r++)
        counts[r] = 1;
    s[d->rank].code = status;
    if (status != GB_OK)
        snprintf(s[d->rank].message, sizeof s[d->rank].message, "%s", gb_error_message());
    int rc = d->allgather(d->ctx, s, sizeof *s, counts);
    if (rc == GB_OK)
        for (size_t r = 0; r < R; r++) {
            if (s[r].code == GB_OK)
                continue;
            rc = r == 0 ? gb_error_set(s[r].code, "%s", s[r].message)
                        : gb_error_set(s[r].code, "rank %zu: %s", r, s[r].message);
            break;
        }
    free(s);
    free(counts);
    return rc;
}
