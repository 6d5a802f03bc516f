/* The analysed revolutions of a tach, the one rule of the chain and of the TE run
 * (docs/tach.md "The analysis window"). */
#include "chain_internal.h"

/* The analysed revolutions: from the first edge of stripe 0 at or after lo to the
 * stripe-0 edge R revolutions later, the last at or before hi. Only edge times decide,
 * so the choice does not depend on S. */
size_t gb_chain_choose_revolutions(const gb_tach *tach, double lo, double hi, size_t *k0_out)
{
    const double *T = gb_tach_edge_times(tach);
    const size_t ne = gb_tach_edge_count(tach), P = (size_t)gb_tach_ppr(tach);
    size_t k0 = (P - (size_t)gb_tach_first_stripe(tach) % P) % P;
    while (k0 < ne && T[k0] < lo)
        k0 += P;
    *k0_out = k0;
    if (k0 >= ne || !(T[k0] <= hi))
        return 0;
    /* the largest R with T[k0 + R P] <= hi (T ascends) */
    size_t r_lo = 0, r_hi = (ne - 1 - k0) / P;
    while (r_lo < r_hi) {
        size_t mid = r_lo + (r_hi - r_lo + 1) / 2;
        if (T[k0 + mid * P] <= hi)
            r_lo = mid;
        else
            r_hi = mid - 1;
    }
    return r_lo;
}

