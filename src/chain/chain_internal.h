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

/* The fine angle grid's rule (docs/angle.md), for the chain and the order maps: the
 * resampler's reconstruction without its anti-alias filter is flat to 0.45 fs and holds
 * nothing from GB_CHAIN_RECON_TOP fs on (what may fold on the fine grid); between two
 * edges the speed may dip below the slowest interval's mean and the slowest knot slope,
 * so the grid is sized for GB_CHAIN_SPEED_SAFETY of it. */
#define GB_CHAIN_RECON_TOP 0.55
#define GB_CHAIN_SPEED_SAFETY 0.95

/* The smallest even 5-smooth number >= n (FFTW's fast sizes). */
size_t gb_chain_fft_size_at_least(size_t n);

#endif
