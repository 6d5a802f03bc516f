/* The second-generation Vold-Kalman order filter (docs/ordertrack.md "Vold-Kalman"):
 * the complex envelopes x_k of K orders at once from the data equation
 * y_i = sum_k x_k(i) e^{i theta_k(i)} + eta_i and the structural equations
 * r_k nabla^p x_k = eps_k, solved in the least-squares sense:
 *   (sum_k r_k^2 D^T D  +  C^H C) x = C^H y,
 * D the p-th backward difference, C the phasors. Unknowns interleaved sample-major
 * (index i K + k), so the matrix is Hermitian positive definite with K p sub-diagonals.
 * p = 1 (docs/ordertrack.md "The block form"): block tridiagonal with K x K blocks whose
 * off-diagonal blocks are diagonal (-Q_i, the structural weights), so the block Cholesky
 * factor's off-diagonal blocks are -Q_{i+1} M_i^H with M_i the inverse of the diagonal
 * block's factor: only the M_i are kept (K^2 doubles per sample, 72 B for three
 * orders against the band's 192: the diagonal is real), factored in one pass with the assembly, solved per
 * signal in place. p = 2, 3: the band factored once with LAPACK's banded Cholesky
 * (zpbtrf), solved per signal (zpbtrs). */
#include "gearbench/ordertrack.h"
#include "gearbench/error.h"

#include "common/big_alloc.h"
#include "dsp_internal.h"
#include "fftw_plan.h"

#include <complex.h>
#include <fftw3.h>
#include <lapacke.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct gb_vold_kalman {
    size_t K, n, kd;          /* orders, samples, sub-diagonals (K p) */
    int p;
    double complex *ab;       /* p > 1: [(kd + 1) n K] the Cholesky factor, LAPACK lower band storage */
    double *m;                /* p = 1: [n K^2] M_i = L_ii^-1, lower triangle packed (block_factor) */
    double *q;                /* p = 1, percent bandwidths: [n K] the weights q_k(i) (NULL: r2) */
    double r2;                /* p = 1, Hz: the one weight */
    const double *const *theta;  /* [K] the caller's phases, [n] each: kept, not copied */
    const double **rows;      /* [K] the copy of the pointers */
    fftw_plan fwd, inv;       /* the Hilbert transform (FFTW_ESTIMATE); execute's own arrays */
};

void gb_vk_options_init(gb_vk_options *opt)
{
    if (opt == NULL)
        return;
    opt->bandwidth = 2.0;
    opt->unit = GB_VK_HZ;
    opt->filter_order = 1;
}

double gb_vk_weight(double bw_hz, double fs, int p)
{
    if (!(bw_hz > 0.0) || !(fs > 0.0) || !(bw_hz < fs) || p < 1 || p > 3 || !isfinite(fs))
        return NAN;
    const double s = 2.0 * sin(M_PI * bw_hz / (2.0 * fs));
    return (M_SQRT2 - 1.0) / pow(s, 2.0 * p);
}

void gb_vold_kalman_destroy(gb_vold_kalman *vk)
{
    if (vk == NULL)
        return;
    free(vk->ab);
    free(vk->m);
    free(vk->q);
    free(vk->rows);
    gb_fftw_destroy(vk->fwd);
    gb_fftw_destroy(vk->inv);
    free(vk);
}

size_t gb_vold_kalman_orders(const gb_vold_kalman *vk) { return vk != NULL ? vk->K : 0; }
size_t gb_vold_kalman_length(const gb_vold_kalman *vk) { return vk != NULL ? vk->n : 0; }

static int check_create(const double *const *theta, size_t K, size_t n, double fs, const gb_vk_options *opt)
{
    if (theta == NULL || opt == NULL || K == 0)
        return gb_error_set(GB_EINVAL, "vold-kalman: no phases, no options or no order");
    if (!(fs > 0.0) || !isfinite(fs))
        return gb_error_set(GB_EINVAL, "vold-kalman: sample rate %g Hz is not positive and finite", fs);
    if (opt->filter_order < 1 || opt->filter_order > 3)
        return gb_error_set(GB_EINVAL, "vold-kalman: filter order %d is not 1, 2 or 3", opt->filter_order);
    if (!(opt->bandwidth > 0.0) || !isfinite(opt->bandwidth))
        return gb_error_set(GB_EINVAL, "vold-kalman: bandwidth %g is not positive", opt->bandwidth);
    if (opt->unit == GB_VK_HZ && !(opt->bandwidth < 0.5 * fs))
        return gb_error_set(GB_EINVAL, "vold-kalman: bandwidth %g Hz is not below fs / 2 = %g Hz",
                            opt->bandwidth, 0.5 * fs);
    if (opt->unit == GB_VK_PERCENT && !(opt->bandwidth <= 100.0))
        return gb_error_set(GB_EINVAL, "vold-kalman: bandwidth %g %% is not in (0, 100] %%", opt->bandwidth);
    if (opt->unit != GB_VK_HZ && opt->unit != GB_VK_PERCENT)
        return gb_error_set(GB_EINVAL, "vold-kalman: unknown bandwidth unit %d", (int)opt->unit);
    const size_t p = (size_t)opt->filter_order;
    if (n < 2 * p + 1)
        return gb_error_set(GB_EINVAL, "vold-kalman: %zu samples are fewer than 2 p + 1 = %zu", n, 2 * p + 1);
    if (K > 64)
        return gb_error_set(GB_EINVAL, "vold-kalman: %zu orders at once (at most 64)", K);
    if (n > (size_t)INT_MAX / K || (K * p + 1) > SIZE_MAX / sizeof(double complex) / (n * K))
        return gb_error_set(GB_EINVAL, "vold-kalman: %zu samples of %zu orders exceed LAPACK's sizes", n, K);
    for (size_t k = 0; k < K; k++) {
        if (theta[k] == NULL)
            return gb_error_set(GB_EINVAL, "vold-kalman: no phase for order %zu", k);
        size_t bad = gb_first_nonfinite(theta[k], n);
        if (bad < n)
            return gb_error_set(GB_EINVAL, "vold-kalman: phase %zu is not finite at sample %zu", k, bad);
        for (size_t i = 1; i < n; i++)
            if (!(fabs(theta[k][i] - theta[k][i - 1]) < M_PI))
                return gb_error_set(GB_EINVAL, "vold-kalman: order %zu reaches fs / 2 = %g Hz at sample %zu "
                                    "(%g Hz): it is not in the sampled band", k, 0.5 * fs, i,
                                    fabs(theta[k][i] - theta[k][i - 1]) * fs / (2.0 * M_PI));
    }
    return GB_OK;
}

/* order k's frequency at sample i (Hz), by the central difference of its phase */
static double order_hz(const double *th, size_t n, size_t i, double fs)
{
    size_t a = i > 0 ? i - 1 : 0, b = i + 1 < n ? i + 1 : n - 1;
    return fabs(th[b] - th[a]) / (double)(b - a) * fs / (2.0 * M_PI);
}

/* the smallest bandwidth (Hz) whose normal equations keep their accuracy in double
 * precision: the matrix's condition 4^p r^2 at most VK_MAX_CONDITION (a relative loss of
 * about 3e-4 in the envelope, measured; docs/ordertrack.md "Numerical limit") */
#define VK_MAX_CONDITION 4.5e12
static double min_bandwidth(double fs, int p)
{
    const double s = pow(pow(4.0, p) * (M_SQRT2 - 1.0) / VK_MAX_CONDITION, 1.0 / (2.0 * p));
    return 2.0 * fs / M_PI * asin(0.5 * s);
}

/* the structural weights r_k^2(m), m < n (percent bandwidths: from the order's frequency
 * at the stencil's centre, never below the numerical limit) */
static double *weights(const double *th, size_t n, double fs, const gb_vk_options *opt, double bmin)
{
    double *q = gb_big_alloc(n * sizeof *q);
    if (q == NULL)
        return NULL;
    const size_t p = (size_t)opt->filter_order;
    for (size_t m = 0; m < n; m++) {
        double bw = m >= p ? opt->bandwidth / 100.0 * order_hz(th, n, m - p / 2, fs) : bmin;
        q[m] = gb_vk_weight(fmax(bw, bmin), fs, opt->filter_order);
    }
    return q;
}

/* The lower band of (sum_k r_k^2 D^T D + C^H C), written column by column (each entry
 * once): column j = i K + l holds rows j .. j + K p; row (i + s) K + l carries the
 * structural sum over the differences m that hold both samples, row i K + k (k >= l)
 * the data term conj(c_k) c_l. */
static void assemble(gb_vold_kalman *vk, const double *const *q, double r2)
{
    const size_t K = vk->K, n = vk->n, kd = vk->kd, p = (size_t)vk->p, ld = kd + 1;
    static const double dcoef[4][4] = { { 1 }, { 1, -1 }, { 1, -2, 1 }, { 1, -3, 3, -1 } };
    const double *d = dcoef[p];
    double complex c[64];
    for (size_t i = 0; i < n; i++) {
        for (size_t k = 0; k < K; k++)
            c[k] = cos(vk->theta[k][i]) + I * sin(vk->theta[k][i]);
        for (size_t l = 0; l < K; l++) {
            double complex *col = vk->ab + (i * K + l) * ld;
            for (size_t off = 0; off <= kd; off++)
                col[off] = 0.0;
            for (size_t k = l; k < K; k++)
                col[k - l] = conj(c[k]) * c[l];
            for (size_t s = 0; s <= p && i + s < n; s++) {
                const size_t m0 = i + s > p ? i + s : p, m1 = i + p < n - 1 ? i + p : n - 1;
                double sum = 0.0;
                for (size_t m = m0; m <= m1; m++)
                    sum += (q != NULL ? q[l][m] : r2) * d[m - i - s] * d[m - i];
                col[s * K] += sum;
            }
        }
    }
}

/* L (the diagonal block's factor, on the stack) packed lower triangle: entry (r, c), r >= c */
#define TRI(r, c) ((r) * ((r) + 1) / 2 + (c))
/* M_i as kept: K^2 doubles per sample, the K real diagonal entries (1 / the pivots)
 * first, then the K (K - 1) / 2 complex entries below the diagonal, (r, c) at
 * r (r - 1) / 2 + c: 72 B per sample for three orders */
#define MDIAG(M, j) ((M)[j])
#define MOFF(M, K, r, c) (((const double complex *)((M) + (K)))[(r) * ((r) - 1) / 2 + (c)])

/* The weight of order l in the difference ending at sample m (1 <= m < n). */
static inline double qw(const gb_vold_kalman *vk, size_t m, size_t l)
{
    return vk->q != NULL ? vk->q[m * vk->K + l] : vk->r2;
}

/* entry (r, c) of M (r >= c) */
static inline double complex mget(const double *M, size_t K, size_t r, size_t c)
{
    return r == c ? MDIAG(M, r) : MOFF(M, K, r, c);
}

/* p = 1, the block Cholesky factor of the block tridiagonal matrix: diagonal blocks
 * A_ii = c_i^H c_i + diag(q(i) [i >= 1] + q(i + 1) [i + 1 < n]) ((k, l) = conj(c_k) c_l),
 * off-diagonal A_{i+1,i} = -Q_{i+1} = -diag(q(i + 1)). Block Cholesky: L_{i+1,i} =
 * -Q_{i+1} M_i^H, S_{i+1} = A_{i+1,i+1} - Q_{i+1} M_i^H M_i Q_{i+1} = L L^H, M_{i+1} =
 * L^-1. GB_EDATA (as zpbtrf's) when a pivot is not positive. */
static inline __attribute__((always_inline)) int block_factor_k(gb_vold_kalman *vk, const size_t K)
{
    const size_t n = vk->n, T = K * K;
    double complex c[64], S[64 * 65 / 2], L[64 * 65 / 2];
    const double *prev = NULL;
    for (size_t i = 0; i < n; i++) {
        for (size_t k = 0; k < K; k++)
            c[k] = cos(vk->theta[k][i]) + I * sin(vk->theta[k][i]);
        for (size_t r = 0; r < K; r++)
            for (size_t cc = 0; cc <= r; cc++)
                S[TRI(r, cc)] = conj(c[r]) * c[cc];
        for (size_t l = 0; l < K; l++)
            S[TRI(l, l)] += (i >= 1 ? qw(vk, i, l) : 0.0) + (i + 1 < n ? qw(vk, i + 1, l) : 0.0);
        if (prev != NULL) {
            /* S -= Q_i (M^H M) Q_i, (M^H M)(r, cc) = sum_{j >= r} conj(M(j, r)) M(j, cc), r >= cc */
            for (size_t r = 0; r < K; r++)
                for (size_t cc = 0; cc <= r; cc++) {
                    double complex sum = 0.0;
                    for (size_t j = r; j < K; j++)
                        sum += conj(mget(prev, K, j, r)) * mget(prev, K, j, cc);
                    S[TRI(r, cc)] -= qw(vk, i, r) * qw(vk, i, cc) * sum;
                }
        }
        /* S = L L^H */
        for (size_t j = 0; j < K; j++) {
            double d = creal(S[TRI(j, j)]);
            for (size_t t = 0; t < j; t++)
                d -= creal(L[TRI(j, t)] * conj(L[TRI(j, t)]));
            if (!(d > 0.0) || !isfinite(d))
                return gb_error_set(GB_EDATA, "vold-kalman: the banded system is not positive definite in "
                                    "floating point (pivot %zu of %zu: sample %zu): two orders have the same "
                                    "phase there, or the bandwidth is too narrow; widen the bandwidth or lower "
                                    "the filter order", i * K + j + 1, n * K, i);
            const double ljj = sqrt(d);
            L[TRI(j, j)] = ljj;
            for (size_t r = j + 1; r < K; r++) {
                double complex v = S[TRI(r, j)];
                for (size_t t = 0; t < j; t++)
                    v -= L[TRI(r, t)] * conj(L[TRI(j, t)]);
                L[TRI(r, j)] = v / ljj;
            }
        }
        /* M = L^-1, lower triangular, column by column */
        double *M = vk->m + i * T;
        double complex *Mo = (double complex *)(M + K);
        for (size_t j = 0; j < K; j++)
            MDIAG(M, j) = 1.0 / creal(L[TRI(j, j)]);
        for (size_t j = 0; j < K; j++)
            for (size_t r = j + 1; r < K; r++) {
                double complex v = L[TRI(r, j)] * MDIAG(M, j);
                for (size_t t = j + 1; t < r; t++)
                    v += L[TRI(r, t)] * Mo[t * (t - 1) / 2 + j];
                Mo[r * (r - 1) / 2 + j] = -v * MDIAG(M, r);
            }
        prev = M;
    }
    return GB_OK;
}

/* p = 1: solve in place, x holding C^H z: forward z_i = M_i (b_i + Q_i M_{i-1}^H z_{i-1}),
 * back x_i = M_i^H (z_i + M_i Q_{i+1} x_{i+1}) */
static inline __attribute__((always_inline)) void block_solve_k(const gb_vold_kalman *vk, double complex *x,
                                                                 const size_t K)
{
    const size_t n = vk->n, T = K * K;
    double complex u[64], v[64];
    for (size_t i = 0; i < n; i++) {
        const double *M = vk->m + i * T;
        double complex *xi = x + i * K;
        for (size_t r = 0; r < K; r++)
            u[r] = xi[r];
        if (i > 0) {
            const double *Mp = vk->m + (i - 1) * T;
            const double complex *zp = x + (i - 1) * K;
            for (size_t r = 0; r < K; r++) {     /* (M^H z)(r) = sum_{j >= r} conj(M(j, r)) z_j */
                double complex s = MDIAG(Mp, r) * zp[r];
                for (size_t j = r + 1; j < K; j++)
                    s += conj(MOFF(Mp, K, j, r)) * zp[j];
                u[r] += qw(vk, i, r) * s;
            }
        }
        for (size_t r = 0; r < K; r++) {
            double complex s = MDIAG(M, r) * u[r];
            for (size_t j = 0; j < r; j++)
                s += MOFF(M, K, r, j) * u[j];
            xi[r] = s;
        }
    }
    for (size_t i = n; i-- > 0;) {
        const double *M = vk->m + i * T;
        double complex *xi = x + i * K;
        for (size_t r = 0; r < K; r++)
            u[r] = xi[r];
        if (i + 1 < n) {
            const double complex *xn = x + (i + 1) * K;
            for (size_t j = 0; j < K; j++)
                v[j] = qw(vk, i + 1, j) * xn[j];
            for (size_t r = 0; r < K; r++) {     /* (M v)(r) = sum_{j <= r} M(r, j) v_j */
                double complex s = MDIAG(M, r) * v[r];
                for (size_t j = 0; j < r; j++)
                    s += MOFF(M, K, r, j) * v[j];
                u[r] += s;
            }
        }
        for (size_t r = 0; r < K; r++) {         /* (M^H u)(r) = sum_{j >= r} conj(M(j, r)) u_j */
            double complex s = MDIAG(M, r) * u[r];
            for (size_t j = r + 1; j < K; j++)
                s += conj(MOFF(M, K, j, r)) * u[j];
            xi[r] = s;
        }
    }
}

/* the loops unrolled for the usual few orders (the same operations in the same order:
 * the same bits as the general loop) */
static int block_factor(gb_vold_kalman *vk)
{
    switch (vk->K) {
    case 1: return block_factor_k(vk, 1);
    case 2: return block_factor_k(vk, 2);
    case 3: return block_factor_k(vk, 3);
    case 4: return block_factor_k(vk, 4);
    default: return block_factor_k(vk, vk->K);
    }
}

static void block_solve(const gb_vold_kalman *vk, double complex *x)
{
    switch (vk->K) {
    case 1: block_solve_k(vk, x, 1); break;
    case 2: block_solve_k(vk, x, 2); break;
    case 3: block_solve_k(vk, x, 3); break;
    case 4: block_solve_k(vk, x, 4); break;
    default: block_solve_k(vk, x, vk->K); break;
    }
}

gb_vold_kalman *gb_vold_kalman_create(const double *const *theta, size_t K, size_t n, double fs,
                                      const gb_vk_options *opt)
{
    if (check_create(theta, K, n, fs, opt) != GB_OK)
        return NULL;
    const double bmin = min_bandwidth(fs, opt->filter_order);
    if (opt->unit == GB_VK_HZ && opt->bandwidth < bmin) {
        gb_error_set(GB_EINVAL, "vold-kalman: a bandwidth of %g Hz is too narrow for filter order %d at %g Hz: "
                     "the banded system would lose its accuracy in double precision; give at least %.3g Hz, "
                     "or a lower filter order (docs/ordertrack.md)", opt->bandwidth, opt->filter_order, fs, bmin);
        return NULL;
    }
    gb_vold_kalman *vk = calloc(1, sizeof *vk);
    if (vk == NULL) {
        gb_error_set(GB_ENOMEM, "vold-kalman: out of memory");
        return NULL;
    }
    vk->K = K;
    vk->n = n;
    vk->p = opt->filter_order;
    vk->kd = K * (size_t)opt->filter_order;
    const size_t nu = n * K, ld = vk->kd + 1, T = K * K;
    const int block = vk->p == 1;
    if (block)
        vk->m = gb_big_alloc(n * T * sizeof *vk->m);
    else
        vk->ab = gb_big_alloc(ld * nu * sizeof *vk->ab);
    vk->rows = malloc(K * sizeof *vk->rows);
    double **q = opt->unit == GB_VK_PERCENT ? calloc(K, sizeof *q) : NULL;
    int rc = (block ? vk->m == NULL : vk->ab == NULL) || vk->rows == NULL ||
             (opt->unit == GB_VK_PERCENT && q == NULL) ? GB_ENOMEM : GB_OK;
    if (rc == GB_OK) {
        for (size_t k = 0; k < K; k++)
            vk->rows[k] = theta[k];
        vk->theta = vk->rows;
    }
    for (size_t k = 0; rc == GB_OK && q != NULL && k < K; k++)
        if ((q[k] = weights(theta[k], n, fs, opt, bmin)) == NULL)
            rc = GB_ENOMEM;
    if (rc == GB_OK) {
        /* planned on arrays of execute's alignment (fftw_malloc), not touched by an
         * ESTIMATE plan and freed at once: execute runs the plans on its own */
        double *in = fftw_malloc(n * sizeof *in);
        fftw_complex *spec = fftw_malloc((n / 2 + 1) * sizeof *spec);
        if (in == NULL || spec == NULL)
            rc = GB_ENOMEM;
        else if ((vk->fwd = gb_fftw_plan_r2c((int)n, in, spec)) == NULL ||
                 (vk->inv = gb_fftw_plan_c2r((int)n, spec, in)) == NULL)
            rc = GB_ENOMEM;
        fftw_free(in);
        fftw_free(spec);
    }
    vk->r2 = opt->unit == GB_VK_HZ ? gb_vk_weight(opt->bandwidth, fs, vk->p) : 0.0;
    if (rc == GB_OK && block && q != NULL) {
        /* the weights sample-major, as the block recursion reads them */
        if ((vk->q = gb_big_alloc(nu * sizeof *vk->q)) == NULL)
            rc = GB_ENOMEM;
        for (size_t i = 0; rc == GB_OK && i < n; i++)
            for (size_t k = 0; k < K; k++)
                vk->q[i * K + k] = q[k][i];
    }
    if (rc == GB_OK && !block)
        assemble(vk, (const double *const *)q, vk->r2);
    for (size_t k = 0; q != NULL && k < K; k++)
        free(q[k]);
    free(q);
    if (rc != GB_OK) {
        gb_error_set(GB_ENOMEM, "vold-kalman: out of memory (%zu MB for %zu samples of %zu orders)",
                     (block ? (T + 2 * K) * n * sizeof(double) : (ld + 1) * nu * sizeof(double complex)) >> 20, n, K);
        gb_vold_kalman_destroy(vk);
        return NULL;
    }
    if (block) {
        if (block_factor(vk) != GB_OK) {
            gb_vold_kalman_destroy(vk);
            return NULL;
        }
        return vk;
    }
    lapack_int info = LAPACKE_zpbtrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)nu, (lapack_int)vk->kd,
                                          (lapack_complex_double *)vk->ab, (lapack_int)ld);
    if (info != 0) {
        if (info > 0)
            gb_error_set(GB_EDATA, "vold-kalman: the banded system is not positive definite in floating "
                         "point (pivot %d of %zu: sample %zu): two orders have the same phase there, or the "
                         "bandwidth is too narrow; widen the bandwidth or lower the filter order",
                         (int)info, nu, (size_t)(info - 1) / K);
        else
            gb_error_set(GB_EINVAL, "vold-kalman: LAPACK zpbtrf refused argument %d", (int)-info);
        gb_vold_kalman_destroy(vk);
        return NULL;
    }
    return vk;
}

/* The right-hand side x[i K + k] = conj(e^{i theta_k(i)}) z_i, z = (y + i H y) / 2, H the
 * Hilbert transform by FFT over the whole signal (circular: its error decays as 1 /
 * distance from the two ends): the positive-frequency half of a real signal, so that the
 * data equation holds no negative-frequency image */
static int rhs(const gb_vold_kalman *vk, const double *y, double complex *x)
{
    const size_t n = vk->n;
    double *in = fftw_malloc(n * sizeof *in);
    fftw_complex *sp = fftw_malloc((n / 2 + 1) * sizeof *sp);
    if (in == NULL || sp == NULL) {
        fftw_free(in);
        fftw_free(sp);
        return gb_error_set(GB_ENOMEM, "vold-kalman: out of memory");
    }
    memcpy(in, y, n * sizeof *in);
    fftw_execute_dft_r2c(vk->fwd, in, sp);
    /* -i sgn(f): bins 1 .. ceil(n/2) - 1; DC and (n even) Nyquist to zero */
    sp[0][0] = sp[0][1] = 0.0;
    for (size_t k = 1; k <= n / 2; k++) {
        const double re = sp[k][0], im = sp[k][1];
        sp[k][0] = im;
        sp[k][1] = -re;
    }
    if (n % 2 == 0)
        sp[n / 2][0] = sp[n / 2][1] = 0.0;
    fftw_execute_dft_c2r(vk->inv, sp, in);
    const double scale = 0.5 / (double)n;
    const size_t K = vk->K;
    for (size_t i = 0; i < n; i++) {
        const double complex z = 0.5 * y[i] + I * (scale * in[i]);
        for (size_t k = 0; k < K; k++)
            x[i * K + k] = z * (cos(vk->theta[k][i]) - I * sin(vk->theta[k][i]));
    }
    fftw_free(in);
    fftw_free(sp);
    return GB_OK;
}

int gb_vold_kalman_execute(const gb_vold_kalman *vk, const double *y, double *const *envelope,
                           double *const *amplitude, double *const *phase, double *const *waveform)
{
    if (vk == NULL || y == NULL)
        return gb_error_set(GB_EINVAL, "vold-kalman: NULL plan or signal");
    const size_t K = vk->K, n = vk->n, nu = n * K;
    size_t bad = gb_first_nonfinite(y, n);
    if (bad < n)
        return gb_error_set(GB_EDATA, "vold-kalman: the signal has NaN/Inf at sample %zu", bad);
    double complex *x = gb_big_alloc(nu * sizeof *x);
    if (x == NULL)
        return gb_error_set(GB_ENOMEM, "vold-kalman: out of memory (%zu MB)", nu * sizeof *x >> 20);
    int rc = rhs(vk, y, x);
    if (rc != GB_OK) {
        free(x);
        return rc;
    }
    lapack_int info = 0;
    if (vk->p == 1)
        block_solve(vk, x);
    else
        info = LAPACKE_zpbtrs_work(LAPACK_COL_MAJOR, 'L', (lapack_int)nu, (lapack_int)vk->kd, 1,
                                   (const lapack_complex_double *)vk->ab, (lapack_int)(vk->kd + 1),
                                   (lapack_complex_double *)x, (lapack_int)nu);
    if (info != 0) {
        free(x);
        return gb_error_set(GB_EINVAL, "vold-kalman: LAPACK zpbtrs refused argument %d", (int)-info);
    }
    for (size_t k = 0; k < K; k++) {
        double *e = envelope != NULL ? envelope[k] : NULL;
        double *a = amplitude != NULL ? amplitude[k] : NULL;
        double *ph = phase != NULL ? phase[k] : NULL;
        double *wv = waveform != NULL ? waveform[k] : NULL;
        for (size_t i = 0; i < n; i++) {
            const double complex v = x[i * K + k];
            if (e != NULL) {
                e[2 * i] = creal(v);
                e[2 * i + 1] = cimag(v);
            }
            if (a != NULL)
                a[i] = 2.0 * cabs(v);
            if (ph != NULL)
                ph[i] = carg(v);
            if (wv != NULL)
                wv[i] = 2.0 * (creal(v) * cos(vk->theta[k][i]) - cimag(v) * sin(vk->theta[k][i]));
        }
    }
    free(x);
    return GB_OK;
}
