/* gearbench/sample.h — sampling for uncertainty propagation (docs/uncertainty.md): a
 * seeded, portable pseudo-random generator (xoshiro256** seeded by splitmix64), Latin
 * hypercube samples of the unit cube, distributions mapped through their inverse CDF
 * (uniform, normal), Saltelli's design for Sobol' indices with the Saltelli 2010
 * first-order and Jansen total-order estimators, and percentile bands of a sample.
 *
 * Portability: every number drawn depends only on the seed, through 64-bit integer
 * arithmetic and correctly rounded IEEE divisions: the same seed gives the same points,
 * bit for bit, on any machine. Thread safety: a gb_rng is plain data (one per thread);
 * the other functions are pure. */
#ifndef GEARBENCH_SAMPLE_H
#define GEARBENCH_SAMPLE_H

#include "gearbench/api.h"
#include "gearbench/synth.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the generator ------------------------------------------------------------------ */

/* Every draw comes from the library's generator, gb_rng (gearbench/synth.h: xoshiro256**
 * seeded through splitmix64), on these streams of the caller's seed. */
#define GB_SAMPLE_STREAM_LHS 0x4c4853u    /* the Latin hypercube ("LHS") */
#define GB_SAMPLE_STREAM_BOOT 0x424f4fu   /* the bootstrap of the Sobol' indices */

/* A uniform double in the open interval (0, 1) from the generator's next output:
 * (k + 0.5) 2^-53, k its top 53 bits, so never 0 or 1. */
GB_API double gb_sample_uniform(gb_rng *r);
/* An unbiased integer in [0, n) (the outputs below 2^64 mod n are drawn again); 0 for
 * n <= 1. */
GB_API uint64_t gb_sample_below(gb_rng *r, uint64_t n);

/* ---- the normal distribution --------------------------------------------------------- */

/* Phi(x) = erfc(-x / sqrt 2) / 2. */
GB_API double gb_normal_cdf(double x);
/* Phi^-1(p) for p in (0, 1): Acklam's rational approximation (relative error < 1.2e-9)
 * refined by one Halley step on erfc, ~1e-15 relative (docs/uncertainty.md); symmetric
 * (Phi^-1(1 - p) = -Phi^-1(p) exactly when 1 - p is exact). -INFINITY at 0, +INFINITY
 * at 1, NAN outside [0, 1] or for NAN. */
GB_API double gb_normal_quantile(double p);

/* ---- distributions ------------------------------------------------------------------- */

typedef enum gb_dist_kind {
    GB_DIST_UNIFORM = 1,   /* a = LO, b = HI, LO < HI */
    GB_DIST_NORMAL = 2     /* a = MEAN, b = SD > 0, truncated at MEAN +- GB_DIST_NORMAL_TAIL SD */
} gb_dist_kind;

/* The normal's truncation in standard deviations: the quantile is clamped to
 * [-6, 6], which moves a probability of 2e-9 onto the bounds, so that a normal has a
 * finite support that a parameter's physical range can be checked against. */
#define GB_DIST_NORMAL_TAIL 6.0

typedef struct gb_dist {
    gb_dist_kind kind;
    double a, b;
} gb_dist;

/* "normal:MEAN:SD" or "uniform:LO:HI" (numbers as strtod reads them, finite; spaces
 * around the fields allowed). GB_EINVAL naming the problem: an unknown distribution, a
 * missing or malformed number, SD <= 0, LO >= HI. */
GB_API int gb_dist_parse(const char *spec, gb_dist *d);
/* The spec back ("normal:0.05:0.005"), each number in the fewest of 15, 16 or 17
 * significant digits that gb_dist_parse restores exactly, into buf[n]. GB_EINVAL for a bad d or a buf too small. */
GB_API int gb_dist_format(const gb_dist *d, char *buf, size_t n);
/* The value of quantile u in (0, 1): LO + u (HI - LO), or MEAN + SD Phi^-1(u) with the
 * standard quantile clamped to +-GB_DIST_NORMAL_TAIL. NAN for u outside (0, 1). */
GB_API double gb_dist_quantile(const gb_dist *d, double u);
/* The smallest and largest values gb_dist_quantile can return: [LO, HI], or
 * MEAN -+ GB_DIST_NORMAL_TAIL SD. */
GB_API void gb_dist_support(const gb_dist *d, double *lo, double *hi);
/* The distribution's mean and standard deviation (uniform: (LO + HI) / 2,
 * (HI - LO) / sqrt 12; normal: MEAN and SD, the truncation neglected). */
GB_API void gb_dist_moments(const gb_dist *d, double *mean, double *sd);

/* ---- Latin hypercube ----------------------------------------------------------------- */

/* n points in (0, 1)^d into u[n * d] (row i = point i, row-major): for each dimension
 * j (in order) a random permutation pi_j of 0..n-1 (Fisher-Yates, n - 1 draws of
 * gb_sample_below from the top down), then for each point i a jitter r in (0, 1):
 * u[i][j] = (pi_j(i) + r) / n. Each of the n strata [m/n, (m+1)/n) of each dimension
 * holds exactly one point. One generator, gb_rng_seed(seed, GB_SAMPLE_STREAM_LHS),
 * draws everything (gb_sample_below, gb_sample_uniform).
 * GB_EINVAL for n == 0, d == 0 or a NULL u; GB_ENOMEM when n * d overflows. */
GB_API int gb_lhs(size_t n, size_t d, uint64_t seed, double *u);

/* ---- Saltelli's design and Sobol' indices (docs/uncertainty.md) ----------------------- */

/* Rows of the design: n (d + 2); 0 when that overflows or n or d is 0. */
GB_API size_t gb_saltelli_rows(size_t n, size_t d);
/* The design in the unit cube into u[gb_saltelli_rows(n, d) * d] (row-major): an LHS of
 * n points in (0, 1)^(2d) (gb_lhs with `seed`) split into A (its first d columns) and B
 * (the last d); rows 0..n-1 are A, n..2n-1 are B, and rows (2 + i) n .. (3 + i) n - 1
 * are AB_i: A with its column i taken from B (i = 0..d-1). Errors as gb_lhs. */
GB_API int gb_saltelli_design(size_t n, size_t d, uint64_t seed, double *u);

typedef struct gb_sobol_result {
    size_t used;        /* base samples j whose d + 2 outputs were all finite */
    double mean, var;   /* of the outputs of A and B together (the population variance) */
} gb_sobol_result;

/* First-order and total Sobol' indices of the model outputs y[gb_saltelli_rows(n, d)]
 * in the design's row order (y_A[j] = y[j], y_B[j] = y[n + j], y_ABi[j] =
 * y[(2 + i) n + j]). Base samples j with any non-finite output are left out. With the
 * outputs centred on the mean f0 of A and B and V their variance:
 *   S_i  = (1/m) sum_j y_B[j] (y_ABi[j] - y_A[j]) / V          (Saltelli et al. 2010)
 *   S_Ti = (1/(2m)) sum_j (y_A[j] - y_ABi[j])^2 / V           (Jansen 1999)
 * into S[d] and ST[d]. When n_boot > 0 and the bound arrays are not NULL, 95 %
 * percentile bootstrap intervals (n_boot resamples of the m samples, drawn by
 * gb_rng_seed(boot_seed, GB_SAMPLE_STREAM_BOOT)) into S_lo/S_hi/ST_lo/ST_hi[d].
 * Fewer than 2 usable samples or V == 0: the indices are NAN (GB_OK). GB_EINVAL for NULL y/S/ST, n or d 0. */
GB_API int gb_sobol_indices(const double *y, size_t n, size_t d, double *S, double *ST,
                            size_t n_boot, uint64_t boot_seed, double *S_lo, double *S_hi,
                            double *ST_lo, double *ST_hi, gb_sobol_result *info);

/* ---- percentile bands ---------------------------------------------------------------- */

typedef struct gb_sample_band {
    size_t n;                       /* finite values used */
    double mean, sd;                /* sd with n - 1 (NAN for n < 2) */
    double min, p5, p50, p95, max;  /* percentiles by linear interpolation between the
                                       order statistics at h = (n - 1) p (numpy's
                                       default); NAN for n == 0 */
} gb_sample_band;

/* The band of the finite values among y[n] (non-finite ones are skipped). GB_EINVAL for
 * a NULL y (n > 0) or out; GB_ENOMEM. */
GB_API int gb_sample_band_compute(const double *y, size_t n, gb_sample_band *out);

#ifdef __cplusplus
}
#endif
#endif
