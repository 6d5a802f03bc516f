/* src/chain/chain_internal.h — what the chain's files share (not public). */
#ifndef GB_CHAIN_INTERNAL_H
#define GB_CHAIN_INTERNAL_H

#include "gearbench/tach.h"

#include <stddef.h>

/* The analysed revolutions of `tach` (docs/tach.md "The analysis window"): from the
 * first edge of stripe 0 at or after lo (*k0_out, its edge index) to the stripe-0 edge R
 * revolutions later, the last at or before hi; returns R (0: not one fits). Edge times
 * alone decide, so the choice never depends on the samples per revolution. */
size_t gb_chain_choose_revolutions(const gb_tach *tach, double lo, double hi, size_t *k0_out);

#endif
