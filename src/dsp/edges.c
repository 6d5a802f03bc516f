/* Pulse edges with sub-sample timing (docs/tach.md "Thresholds"): a given
 * threshold, or automatic levels from a two-cluster split of the sample histogram with
 * the threshold midway, hysteresis, then the crossing of the band-limited signal
 * reconstructed by Kaiser-windowed sinc interpolation, refined by bracketed Newton
 * steps. A linear crossing is biased by the edge's sub-sample phase; the reconstruction
 * is not (to ~1e-5 sample with 32 taps each side). With the automatic threshold every
 * edge is checked against its own step (levels that droop or wander: AC coupling), and
 * channels whose levels drift through the threshold or hold no two levels are read as
 * steps, each timed at its own midpoint. */
#include "gearbench/tach.h"
#include "gearbench/error.h"
#include "common/trace.h"
#include "dsp_internal.h"
#include "tach_internal.h"
#include "common/threads.h"

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

enum {
    HIST_BINS = 8192,
    KERNEL_TABLE = 256,  /* kernel table points per sample */
    STEP_GAP = 3,        /* samples between an edge and the samples that give its levels */
    STEP_WIN = 8         /* samples on each side that give an edge's own levels */
};

void gb_edge_options_init(gb_edge_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->threshold = NAN;
    opt->hysteresis = 0.1;
    opt->polarity = GB_EDGE_RISING;
    opt->method = GB_EDGE_SINC;
    opt->sinc_half_width = 32;
}

/* ---- levels --------------------------------------------------------------------------- */

/* the q-quantile (q in [0, 1]) of the samples in bins [b0, b1), linear inside a bin */
static double hist_quantile(const size_t *h, size_t b0, size_t b1, double lo, double width, double q)
{
    size_t total = 0;
    for (size_t b = b0; b < b1; b++)
        total += h[b];
    if (total == 0)
        return lo + width * (double)b0;
    double goal = q * (double)total, acc = 0.0;
    for (size_t b = b0; b < b1; b++) {
        if (acc + (double)h[b] >= goal && h[b] > 0) {
            double f = (goal - acc) / (double)h[b];
            return lo + width * ((double)b + f);
        }
        acc += (double)h[b];
    }
    return lo + width * (double)b1;
}

/* The histogram of x over [lo, lo + HIST_BINS width), the ends clamped into the end
 * bins. A pulse train puts most samples into a few bins, so one counter would be
 * incremented back to back through memory: four interleaved sub-histograms (32-bit,
 * folded every 2^30 samples) keep those increments independent. The bins of 256
 * samples at a time are computed first, in a loop the compiler vectorises (the AVX2
 * clone: four at once), then counted: the same counts, in half the time. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static void fill_hist(size_t *h, uint32_t *sub, const double *x, size_t n, double lo, double width)
{
    enum { RUN = 256 };
    memset(h, 0, HIST_BINS * sizeof *h);
    const double scale = 1.0 / width;
    int32_t bin[RUN];
    for (size_t start = 0; start < n; start += (size_t)1 << 30) {
        size_t end = n - start > ((size_t)1 << 30) ? start + ((size_t)1 << 30) : n;
        memset(sub, 0, 4 * HIST_BINS * sizeof *sub);
        for (size_t i0 = start; i0 < end; i0 += RUN) {
            const size_t m = end - i0 < RUN ? end - i0 : RUN;
            for (size_t k = 0; k < m; k++) {
                /* clamps that compile to minpd/maxpd (x is finite here; fmin is a call) */
                double p = (x[i0 + k] - lo) * scale;
                p = p > 0.0 ? p : 0.0;
                p = p < HIST_BINS - 1.0 ? p : HIST_BINS - 1.0;
                bin[k] = (int32_t)p;
            }
            /* i0 is a multiple of 4: sample i0 + k goes to sub-histogram k & 3 */
            size_t k = 0;
            for (; k + 4 <= m; k += 4) {
                sub[bin[k]]++;
                sub[HIST_BINS + bin[k + 1]]++;
                sub[2 * HIST_BINS + bin[k + 2]]++;
                sub[3 * HIST_BINS + bin[k + 3]]++;
            }
            for (; k < m; k++)
                sub[(k & 3) * HIST_BINS + (size_t)bin[k]]++;
        }
        for (size_t b = 0; b < HIST_BINS; b++)
            h[b] += (size_t)sub[b] + sub[HIST_BINS + b] + sub[2 * HIST_BINS + b] + sub[3 * HIST_BINS + b];
    }
}

typedef struct levels {
    double low, high, spread;
} levels;

/* The extremes of x[n] and 1 when every sample is finite (the carry trick of
 * gb_first_nonfinite, in the same vectorised pass); 0 on a NaN/Inf. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static int min_max_finite(const double *x, size_t n, double *mn_out, double *mx_out)
{
    const uint64_t expo = 0x7ff0000000000000ull, one = 1ull << 52, sign = 1ull << 63;
    uint64_t acc = 0;
    double mn = INFINITY, mx = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        uint64_t u;
        memcpy(&u, x + i, sizeof u);
        acc |= (u & expo) + one;
        mn = x[i] < mn ? x[i] : mn;
        mx = x[i] > mx ? x[i] : mx;
    }
    *mn_out = mn;
    *mx_out = mx;
    return !(acc & sign);
}

/* The samples the levels are estimated from: x[n] in memory, or samples [i0, i0 + n)
 * of a source, walked a window at a time (the counts of a histogram do not depend on
 * how the samples are split, so both give the same bits). */
enum { WALK = 65536 };
typedef struct walker {
    const double *x;              /* whole, or NULL: src */
    const gb_sample_source *src;
    size_t i0, n;
} walker;

/* x[a, b) of w (b - a <= WALK unless in memory); NULL after a read error */
static const double *walk_get(const walker *w, size_t a, size_t b)
{
    return w->x != NULL ? w->x + a : gb_sample_window(w->src, w->i0 + a, w->i0 + b);
}

static size_t walk_step(const walker *w)
{
    return w->x != NULL ? (w->n > 0 ? w->n : 1) : WALK;
}

/* ---- the levels' two passes over a channel in memory, on several threads ----
 * Blocks of at least LEVEL_BLOCK samples on gb_threads() threads (the edges' own
 * count, common/threads.h): the extremes are the blocks' combined in block order (what
 * the pass over the whole gives: the first of equal values kept), the histogram the sum
 * of each thread's counts (integers: the same on any count and split). */
enum { LEVEL_BLOCK = 1 << 17, LEVEL_MAX_THREADS = 16 };

typedef struct level_job {
    const double *x;
    size_t n, nb;                  /* nb blocks of x[n] */
    double lo, width;              /* the histogram's range */
    double *mn, *mx;               /* [nb] each block's extremes */
    unsigned char *finite;         /* [nb] */
    size_t *h[LEVEL_MAX_THREADS];  /* each thread's counts, its scratch */
    size_t *hw[LEVEL_MAX_THREADS];
    uint32_t *sub[LEVEL_MAX_THREADS];
} level_job;

static void block_range(const level_job *j, size_t b, size_t *a, size_t *m)
{
    /* block starts are multiples of 4, as fill_hist's sub-histograms expect of the
     * whole channel's samples (the counts do not depend on it) */
    const size_t per = ((j->n + j->nb - 1) / j->nb + 3) & ~(size_t)3;
    *a = b * per < j->n ? b * per : j->n;
    *m = j->n - *a < per ? j->n - *a : per;
}

static void extremes_block(void *ctx, size_t b, int t)
{
    (void)t;
    level_job *j = ctx;
    size_t a, m;
    block_range(j, b, &a, &m);
    j->mn[b] = INFINITY;
    j->mx[b] = -INFINITY;
    j->finite[b] = m == 0 || (unsigned char)min_max_finite(j->x + a, m, &j->mn[b], &j->mx[b]);
}

static void hist_block(void *ctx, size_t b, int t)
{
    level_job *j = ctx;
    size_t a, m;
    block_range(j, b, &a, &m);
    if (m == 0)
        return;
    fill_hist(j->hw[t], j->sub[t], j->x + a, m, j->lo, j->width);
    for (size_t k = 0; k < HIST_BINS; k++)
        j->h[t][k] += j->hw[t][k];
}

static void level_job_free(level_job *j)
{
    free(j->mn);
    free(j->mx);
    free(j->finite);
    for (int q = 0; q < LEVEL_MAX_THREADS; q++) {
        free(j->h[q]);
        free(j->hw[q]);
        free(j->sub[q]);
    }
}

/* The job for x[n] on nt threads (its buffers allocated): GB_OK, or GB_ENOTIMPL (not
 * set) when x is better done in one pass (short, one thread, or no memory). */
static int level_job_init(level_job *j, const double *x, size_t n, int *nt)
{
    memset(j, 0, sizeof *j);
    int t = gb_threads();
    if (t > LEVEL_MAX_THREADS)
        t = LEVEL_MAX_THREADS;
    if (t < 2 || n < 2 * (size_t)LEVEL_BLOCK)
        return GB_ENOTIMPL;
    size_t nb = n / LEVEL_BLOCK;
    if (nb > 4 * (size_t)t)
        nb = 4 * (size_t)t;
    if ((size_t)t > nb)
        t = (int)nb;
    j->x = x;
    j->n = n;
    j->nb = nb;
    j->mn = malloc(nb * sizeof *j->mn);
    j->mx = malloc(nb * sizeof *j->mx);
    j->finite = malloc(nb);
    int ok = j->mn != NULL && j->mx != NULL && j->finite != NULL;
    for (int q = 0; ok && q < t; q++) {
        j->h[q] = malloc(HIST_BINS * sizeof *j->h[q]);
        j->hw[q] = malloc(HIST_BINS * sizeof *j->hw[q]);
        j->sub[q] = malloc(4 * HIST_BINS * sizeof *j->sub[q]);
        ok = j->h[q] != NULL && j->hw[q] != NULL && j->sub[q] != NULL;
    }
    *nt = t;
    if (!ok) {
        level_job_free(j);
        return GB_ENOTIMPL;
    }
    return GB_OK;
}

/* The extremes of x[n] (GB_OK), or the first non-finite sample's error. */
static int extremes_parallel(level_job *j, int nt, double *mn_out, double *mx_out)
{
    gb_parallel_for(j->nb, nt, extremes_block, j);
    double mn = INFINITY, mx = -INFINITY;
    for (size_t b = 0; b < j->nb; b++) {
        if (!j->finite[b]) {
            size_t a, m;
            block_range(j, b, &a, &m);
            size_t bad = a + gb_first_nonfinite(j->x + a, m);
            return gb_error_set(GB_EDATA, "pulse channel is not finite at sample %zu (%g)", bad, j->x[bad]);
        }
        mn = j->mn[b] < mn ? j->mn[b] : mn;
        mx = j->mx[b] > mx ? j->mx[b] : mx;
    }
    *mn_out = mn;
    *mx_out = mx;
    return GB_OK;
}

/* h[HIST_BINS] = the histogram of x[n] over [lo, lo + HIST_BINS width) */
static void hist_parallel(level_job *j, int nt, double lo, double width, size_t *h)
{
    j->lo = lo;
    j->width = width;
    for (int q = 0; q < nt; q++)
        memset(j->h[q], 0, HIST_BINS * sizeof *j->h[q]);
    gb_parallel_for(j->nb, nt, hist_block, j);
    memset(h, 0, HIST_BINS * sizeof *h);
    for (int q = 0; q < nt; q++)
        for (size_t k = 0; k < HIST_BINS; k++)
            h[k] += j->h[q][k];
}

/* The histogram of x[n] over its robust range: a coarse pass over the full range finds
 * the 0.1 % and 99.9 % quantiles (rare spikes excluded), a second histogram over that
 * range padded by 5 % gives the levels. *h (HIST_BINS, malloc'd) for the caller. */
static int robust_hist_walk(const walker *w, size_t **h_out, double *lo_out, double *width_out)
{
    const size_t n = w->n, step = walk_step(w);
    if (n < 2 || (w->x == NULL && w->src == NULL))
        return gb_error_set(GB_EDATA, "pulse channel has %zu samples: no pulses", n);
    /* a channel in memory on several threads (the same extremes and counts) */
    level_job job;
    int nt = 1;
    const int par = w->x != NULL && level_job_init(&job, w->x, n, &nt) == GB_OK;
    double mn = INFINITY, mx = -INFINITY;
    if (par && extremes_parallel(&job, nt, &mn, &mx) != GB_OK) {
        level_job_free(&job);
        return gb_error_code();
    }
    for (size_t a = 0; !par && a < n; a += step) {
        const size_t m = n - a < step ? n - a : step;
        const double *p = walk_get(w, a, a + m);
        if (p == NULL)
            return gb_error_code();
        double wmn, wmx;
        if (!min_max_finite(p, m, &wmn, &wmx)) {
            size_t bad = gb_first_nonfinite(p, m);
            return gb_error_set(GB_EDATA, "pulse channel is not finite at sample %zu (%g)", a + bad, p[bad]);
        }
        mn = wmn < mn ? wmn : mn;
        mx = wmx > mx ? wmx : mx;
    }
    if (!(mx > mn) || (mx - mn) <= 1e-12 * fmax(fabs(mx), fabs(mn))) {
        if (par)
            level_job_free(&job);
        return gb_error_set(GB_EDATA, "pulse channel is constant (%g): no pulses", mn);
    }
    size_t *h = malloc(HIST_BINS * sizeof *h), *hw = malloc(HIST_BINS * sizeof *hw);
    uint32_t *sub = malloc(4 * HIST_BINS * sizeof *sub);
    if (h == NULL || hw == NULL || sub == NULL) {
        free(h);
        free(hw);
        free(sub);
        if (par)
            level_job_free(&job);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    double lo = mn, width = (mx - mn) / HIST_BINS;
    int rc = GB_OK;
    for (int pass = 0; rc == GB_OK && pass < 2; pass++) {
        if (pass == 1) {
            double r0 = hist_quantile(h, 0, HIST_BINS, mn, width, 0.001);
            double r1 = hist_quantile(h, 0, HIST_BINS, mn, width, 0.999);
            double pad = 0.05 * (r1 - r0) + 2.0 * width;
            double hi = fmin(mx, r1 + pad);
            /* the padded robust range is the full one when no spike lies beyond the
             * pad (a clean pulse train, its ringing inside the 0.1 % quantiles): the
             * histogram made is the one asked for */
            if (fmax(mn, r0 - pad) == mn && hi == mx)
                break;
            lo = fmax(mn, r0 - pad);
            width = (hi - lo) / HIST_BINS;
        }
        if (par) {
            hist_parallel(&job, nt, lo, width, h);
            continue;
        }
        memset(h, 0, HIST_BINS * sizeof *h);
        for (size_t a = 0; a < n; a += step) {
            const size_t m = n - a < step ? n - a : step;
            const double *p = walk_get(w, a, a + m);
            if (p == NULL) {
                rc = gb_error_code();
                break;
            }
            fill_hist(hw, sub, p, m, lo, width);
            for (size_t b = 0; b < HIST_BINS; b++)
                h[b] += hw[b];
        }
    }
    free(sub);
    free(hw);
    if (par)
        level_job_free(&job);
    if (rc != GB_OK) {
        free(h);
        return rc;
    }
    *h_out = h;
    *lo_out = lo;
    *width_out = width;
    return GB_OK;
}

/* *indistinct (may be NULL) is set when the failure is "no two distinct levels" */
static int estimate_levels_walk(const walker *w, levels *lv, double *range, int *indistinct)
{
    if (indistinct != NULL)
        *indistinct = 0;
    size_t *h;
    double lo, width;
    int rc = robust_hist_walk(w, &h, &lo, &width);
    if (rc != GB_OK)
        return rc;
    const double hi = lo + width * HIST_BINS;
    /* two-cluster split: the threshold midway between the medians of both sides */
    size_t split = HIST_BINS / 2;
    double low = lo, high = hi;
    for (int it = 0; it < 100; it++) {
        low = hist_quantile(h, 0, split, lo, width, 0.5);
        high = hist_quantile(h, split, HIST_BINS, lo, width, 0.5);
        double mid = 0.5 * (low + high);
        size_t s2 = (size_t)fmax(1.0, fmin(HIST_BINS - 1.0, floor((mid - lo) / width + 0.5)));
        if (s2 == split)
            break;
        split = s2;
    }
    /* spread of each cluster: interquartile range / 1.349 (sigma for Gaussian noise) */
    double s_lo = (hist_quantile(h, 0, split, lo, width, 0.75) -
                   hist_quantile(h, 0, split, lo, width, 0.25)) / 1.349;
    double s_hi = (hist_quantile(h, split, HIST_BINS, lo, width, 0.75) -
                   hist_quantile(h, split, HIST_BINS, lo, width, 0.25)) / 1.349;
    if (range != NULL)
        *range = hist_quantile(h, 0, HIST_BINS, lo, width, 0.999) -
                 hist_quantile(h, 0, HIST_BINS, lo, width, 0.001);
    free(h);
    double spread = fmax(s_lo, s_hi);
    if (indistinct != NULL)
        *indistinct = !(high - low > 6.0 * spread);
    if (!(high - low > 6.0 * spread))
        return gb_error_set(GB_EDATA, "pulse channel has no two distinct levels (%g and %g are "
                            "only %.2g times the noise apart): no pulses for the automatic "
                            "threshold; if the pulses are plain to see, give the threshold "
                            "(--threshold V, docs/tach.md)", low, high,
                            spread > 0.0 ? (high - low) / spread : 0.0);
    lv->low = low;
    lv->high = high;
    lv->spread = spread;
    return GB_OK;
}

/* The levels about a given threshold, for the hysteresis span only: the medians of
 * the samples below and above it (noise moves them by little, and nothing is
 * refused for noise). A side without samples: the channel's robust extreme. */
static int levels_about_walk(const walker *w, double thr, levels *lv)
{
    size_t *h;
    double lo, width;
    int rc = robust_hist_walk(w, &h, &lo, &width);
    if (rc != GB_OK)
        return rc;
    double pos = (thr - lo) / width;
    size_t split = pos <= 0.0 ? 0 : pos >= HIST_BINS ? HIST_BINS : (size_t)ceil(pos);
    lv->low = split > 0 ? hist_quantile(h, 0, split, lo, width, 0.5) : lo;
    lv->high = split < HIST_BINS ? hist_quantile(h, split, HIST_BINS, lo, width, 0.5)
                                 : lo + width * HIST_BINS;
    lv->spread = 0.0;
    free(h);
    return GB_OK;
}

static int estimate_levels(const double *x, size_t n, levels *lv, double *range, int *indistinct)
{
    if (indistinct != NULL)
        *indistinct = 0;
    if (x == NULL || n < 2)
        return gb_error_set(GB_EDATA, "pulse channel has %zu samples: no pulses", n);
    const walker w = { .x = x, .n = n };
    return estimate_levels_walk(&w, lv, range, indistinct);
}

static int levels_about(const double *x, size_t n, double thr, levels *lv)
{
    if (x == NULL || n < 2)
        return gb_error_set(GB_EDATA, "pulse channel has %zu samples: no pulses", n);
    const walker w = { .x = x, .n = n };
    return levels_about_walk(&w, thr, lv);
}

int gb_edges_levels(const double *x, size_t n, double *low, double *high)
{
    levels lv;
    int rc = estimate_levels(x, n, &lv, NULL, NULL);
    if (rc != GB_OK)
        return rc;
    if (low != NULL)
        *low = lv.low;
    if (high != NULL)
        *high = lv.high;
    return GB_OK;
}

/* ---- the reconstruction kernel: sinc(u) * Kaiser(u / N), tabulated with its slope ---- */

/* The table is stored by phase: row r (r = 0..KERNEL_TABLE) holds K(j + r / T) and its
 * slope per table step for the taps j = 0..N-1, so that every tap of one evaluation
 * reads the same row pair and shares one set of Hermite weights. */
typedef struct kernel {
    int half;          /* N */
    int stride;        /* N rounded up to a multiple of 4: the rows' length, zero-padded */
    double *k, *dk;    /* [KERNEL_TABLE + 1][stride]: K and dK/du / KERNEL_TABLE */
} kernel;

static int kernel_build(kernel *kn, int half)
{
    kn->half = half;
    kn->stride = (half + 3) / 4 * 4;
    const size_t rows = KERNEL_TABLE + 1, len = rows * (size_t)kn->stride;
    kn->k = calloc(len, sizeof *kn->k);
    kn->dk = calloc(len, sizeof *kn->dk);
    if (kn->k == NULL || kn->dk == NULL) {
        free(kn->k);
        free(kn->dk);
        kn->k = kn->dk = NULL;
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    /* beta grows with the length: the main lobe stays narrow enough for signal content
     * up to ~0.49 fs while the side lobes fall (chosen by scanning beta per length) */
    double beta = 2.5 + 0.165 * half;
    double i0b = gb_bessel_i0(beta);
    for (size_t r = 0; r < rows; r++) {
        for (int j = 0; j < half; j++) {
            size_t i = (size_t)j * KERNEL_TABLE + r;   /* u = i / KERNEL_TABLE */
            double u = (double)i / KERNEL_TABLE, q = u / half;
            double s2 = 1.0 - q * q;
            double s = s2 > 0.0 ? sqrt(s2) : 0.0;
            double w = gb_bessel_i0(beta * s) / i0b;
            /* dw/du = beta I1(beta s) / I0(beta) * ds/du, ds/du = -u / (N^2 s) */
            double dw = -beta * beta * gb_bessel_i1_over_x(beta * s) / i0b * u / ((double)half * half);
            double sinc, dsinc;
            if (u == 0.0) {
                sinc = 1.0;
                dsinc = 0.0;
            } else {
                double pu = M_PI * u;
                sinc = sin(pu) / pu;
                dsinc = (cos(pu) - sinc) / u;
            }
            double kv = sinc * w, dv = dsinc * w + sinc * dw;
            if (i == (size_t)half * KERNEL_TABLE)
                kv = 0.0;   /* sinc(N) = 0 exactly; the slope stays the one-sided one */
            kn->k[r * (size_t)kn->stride + (size_t)j] = kv;
            kn->dk[r * (size_t)kn->stride + (size_t)j] = dv / KERNEL_TABLE;
        }
    }
    return GB_OK;
}

/* The kernel of half-width `half` (4..64): built once per process (8 000 Bessel and
 * sine evaluations for the usual 32) and kept, read-only, for every later call and
 * thread. NULL after gb_error_set when out of memory. */
static const kernel *kernel_get(int half)
{
    static kernel cache[65];
    static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
    pthread_mutex_lock(&lock);
    const kernel *kn = &cache[half];
    if (cache[half].k == NULL && kernel_build(&cache[half], half) != GB_OK)
        kn = NULL;
    pthread_mutex_unlock(&lock);
    return kn;
}

/* The reconstruction at a point reads one pair of table rows, r and r + 1, and mixes
 * them with cubic Hermite weights at the fraction f of the table step: K(j + v) =
 * w0 k_r[j] + w1 dk_r[j] + w2 k_{r+1}[j] + w3 dk_{r+1}[j]. The weights do not depend on
 * j, so sum_j x[j] K(j + v) is the same mix of four dot products of x with those rows,
 * and the slope the mix with the weights' derivatives: the dot products of a row pair
 * are formed once and serve every Newton step that stays in it (most do: a table step
 * is 1/256 sample, the steps after the first are smaller). */
typedef struct row_sums {
    size_t r;      /* the pair's first row; SIZE_MAX: none yet */
    double p[4];   /* x . k_r, x . dk_r, x . k_{r+1}, x . dk_{r+1} */
} row_sums;

/* four partial sums by j mod 4 over j < stride (x zero-padded beyond N, like the table
 * rows), added in a fixed order, so that the vector clones give the same bits */
static inline double dot_row(const double *x, const double *row, int stride)
{
    double f[4] = { 0.0, 0.0, 0.0, 0.0 };
    for (int j = 0; j < stride; j += 4)
        for (int l = 0; l < 4; l++)
            f[l] += x[j + l] * row[j + l];
    return (f[0] + f[2]) + (f[1] + f[3]);
}

/* sum_j x[j] K(j + v) and sum_j x[j] K'(j + v), v in [0, 1], through the side's cache */
static inline void taps(const kernel *kn, const double *x, double v, row_sums *rs, double *val,
                        double *slope)
{
    double t = v * KERNEL_TABLE;
    size_t r = (size_t)t;
    if (r >= KERNEL_TABLE)
        r = KERNEL_TABLE - 1;
    if (r != rs->r) {
        const size_t N = (size_t)kn->stride;
        const double *y0 = kn->k + r * N, *m0 = kn->dk + r * N;
        rs->p[0] = dot_row(x, y0, kn->stride);
        rs->p[1] = dot_row(x, m0, kn->stride);
        rs->p[2] = dot_row(x, y0 + N, kn->stride);
        rs->p[3] = dot_row(x, m0 + N, kn->stride);
        rs->r = r;
    }
    const double f = t - (double)r, f2 = f * f, f3 = f2 * f;
    const double *p = rs->p;
    *val = (2.0 * f3 - 3.0 * f2 + 1.0) * p[0] + (f3 - 2.0 * f2 + f) * p[1] +
           (3.0 * f2 - 2.0 * f3) * p[2] + (f3 - f2) * p[3];
    *slope = ((6.0 * f2 - 6.0 * f) * p[0] + (3.0 * f2 - 4.0 * f + 1.0) * p[1] +
              (6.0 * f - 6.0 * f2) * p[2] + (3.0 * f2 - 2.0 * f) * p[3]) * KERNEL_TABLE;
}

/* the reconstructed signal minus thr at k + u, u in [0, 1], and its slope, from the
 * edge's window: the taps behind (xb[j] = x[k - j], weight K(j + u)) and ahead
 * (xa[j] = x[k + 1 + j], weight K(j + 1 - u), slope negated) */
static inline double recon(const kernel *kn, const double *xb, const double *xa, double u,
                           double thr, row_sums *cb, row_sums *ca, double *slope)
{
    double fb, db, fa, da;
    taps(kn, xb, u, cb, &fb, &db);
    taps(kn, xa, 1.0 - u, ca, &fa, &da);
    *slope = db - da;
    return (fb + fa) - thr;
}

/* crossing in (0, 1] of the interval [k, k+1], where f(0) and f(1) bracket zero.
 * Bracketed Newton; it stops when the step falls below 1e-13 or when the error left
 * after the step, estimated from the quadratic convergence of the last two Newton
 * steps (e_next ~ C step^2, C ~ step / previous^2), is below 1e-14 sample: that saves
 * the last evaluation, which would only confirm the answer.
 *
 * The window is copied once per edge (behind reversed, both zero-padded to the table's
 * stride), so that every evaluation reads both halves forwards; the AVX2 clone gives
 * the same bits (IEEE operations in the same order, no contraction in ISO C). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static double refine_sinc(const kernel *kn, const double *x, size_t k, double thr, double u0)
{
    double xb[64], xa[64];
    for (int j = 0; j < kn->stride; j++) {
        int in = j < kn->half;
        xb[j] = in ? x[k - (size_t)j] : 0.0;
        xa[j] = in ? x[k + 1 + (size_t)j] : 0.0;
    }
    double lo = 0.0, hi = 1.0;
    double flo = x[k] - thr;   /* the interpolant passes through the samples */
    double u = u0, prev = NAN; /* the previous Newton step, NAN after a bisection */
    row_sums cb = { SIZE_MAX, { 0.0, 0.0, 0.0, 0.0 } }, ca = cb;
    for (int it = 0; it < 50; it++) {
        double df, f = recon(kn, xb, xa, u, thr, &cb, &ca, &df);
        if (f == 0.0)
            return u;
        if ((f < 0.0) == (flo < 0.0))
            lo = u;
        else
            hi = u;
        double next = df != 0.0 ? u - f / df : -1.0;
        int newton = next > lo && next < hi;
        if (!newton)
            next = 0.5 * (lo + hi);
        double step = fabs(next - u);
        if (step < 1e-13)
            return next;
        if (newton && prev > 0.0 && step < 1e-6 && step * step * step < 1e-14 * prev * prev)
            return next;
        prev = newton ? step : NAN;
        u = next;
        if (hi - lo < 1e-13)
            break;
    }
    return u;
}

/* v[m] ascending: eight values through a 19-comparator network (branch-free, the same
 * order an insertion sort gives: a sort is a sort), fewer by insertion */
static void sort_small(double *v, size_t m)
{
    if (m == 8) {
        static const unsigned char net[19][2] = {
            {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}, {0, 1}, {2, 3},
            {4, 5}, {6, 7}, {2, 4}, {3, 5}, {1, 4}, {3, 6}, {1, 2}, {3, 4}, {5, 6} };
        for (int c = 0; c < 19; c++) {
            const double x = v[net[c][0]], y = v[net[c][1]];
            v[net[c][0]] = x < y ? x : y;
            v[net[c][1]] = x < y ? y : x;
        }
        return;
    }
    for (size_t p = 1; p < m; p++)
        for (size_t q = p; q > 0 && v[q - 1] > v[q]; q--) {
            double t = v[q];
            v[q] = v[q - 1];
            v[q - 1] = t;
        }
}

/* a[m] and b[m] ascending, each as sort_small sorts it. For m = 8 (the usual window)
 * both go through sort_small's network at once, a in the low and b in the high lane of
 * SSE2 pairs kept in registers: minpd(x, y) is x < y ? x : y and maxpd(y, x) is
 * x < y ? y : x lane by lane, so every value lands where sort_small puts it (the loop
 * over the table compiles to branches through memory, mispredicted half the time: a
 * third of the edge stage's time went there). */
static void sort_small_pair(double *a, double *b, size_t m)
{
#if defined(__SSE2__)
    if (m == 8) {
        __m128d v[8];
        for (int i = 0; i < 8; i++)
            v[i] = _mm_set_pd(b[i], a[i]);
#define CMPX(i, j)                                                                         \
    do {                                                                                   \
        const __m128d x_ = v[i], y_ = v[j];                                                \
        v[i] = _mm_min_pd(x_, y_);                                                         \
        v[j] = _mm_max_pd(y_, x_);                                                         \
    } while (0)
        CMPX(0, 2); CMPX(1, 3); CMPX(4, 6); CMPX(5, 7); CMPX(0, 4); CMPX(1, 5); CMPX(2, 6);
        CMPX(3, 7); CMPX(0, 1); CMPX(2, 3); CMPX(4, 5); CMPX(6, 7); CMPX(2, 4); CMPX(3, 5);
        CMPX(1, 4); CMPX(3, 6); CMPX(1, 2); CMPX(3, 4); CMPX(5, 6);
#undef CMPX
        for (int i = 0; i < 8; i++) {
            _mm_storel_pd(a + i, v[i]);
            _mm_storeh_pd(b + i, v[i]);
        }
        return;
    }
#endif
    sort_small(a, m);
    sort_small(b, m);
}

static double median_sorted(const double *v, size_t m)
{
    return m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
}

/* the noise of the two window medians' midpoint, from each window's median absolute
 * deviation (sigma = 1.4826 MAD; a median of m samples has sigma sqrt(pi / 2m)) */
static double mid_noise(const double *a, size_t na, double ma, const double *b, size_t nb, double mb)
{
    double da[STEP_WIN], db[STEP_WIN];
    for (size_t i = 0; i < na; i++)
        da[i] = fabs(a[i] - ma);
    for (size_t i = 0; i < nb; i++)
        db[i] = fabs(b[i] - mb);
    if (na == nb) {
        sort_small_pair(da, db, na);
    } else {
        sort_small(da, na);
        sort_small(db, nb);
    }
    double sa = 1.4826 * median_sorted(da, na), sb = 1.4826 * median_sorted(db, nb);
    return 0.5 * sqrt(M_PI / 2.0 * (sa * sa / (double)na + sb * sb / (double)nb));
}

/* The levels of the step that xs (rising) crosses thr on between samples k and k+1:
 * the medians of up to STEP_WIN samples from STEP_GAP samples before k backwards and
 * from STEP_GAP after k + 1 forwards (outside the band-limited transition, symmetric
 * about k + 1/2), each side ending 2 STEP_GAP samples before the signal crosses back
 * over thr beyond the transition (outside the neighbouring edge's transition and most
 * of its ringing; crossings within STEP_GAP samples are this step's own ringing). 0
 * when the neighbouring edges leave no room for min_m samples on both sides. */
static int step_levels(const double *xs, size_t n, size_t k, double thr, size_t min_m,
                       double *pre, double *post, double *noise)
{
    enum { REACH = STEP_GAP + STEP_WIN + 2 * STEP_GAP };
    double a[STEP_WIN], b[STEP_WIN];
    /* m samples on each side at the same offsets from the crossing (the step's own
     * ringing, antisymmetric about its midpoint, cancels), fewer where the neighbouring
     * edge comes within 2 STEP_GAP samples of the window */
    size_t m = STEP_WIN;
    for (size_t j = 1 + STEP_GAP; j <= REACH && j <= k; j++)
        if (xs[k - j] >= thr) {
            /* sample k - j is across: the window may reach k - j + 1 + 2 STEP_GAP */
            size_t room = j >= 1 + 3 * STEP_GAP ? j - 1 - 3 * STEP_GAP + 1 : 0;
            if (room < m)
                m = room;
            break;
        }
    for (size_t j = 1 + STEP_GAP; j <= REACH; j++) {
        if (k + 1 + j >= n) {
            size_t room = j - 1 >= STEP_GAP ? j - 1 - STEP_GAP : 0;
            if (room < m)
                m = room;
            break;
        }
        if (xs[k + 1 + j] < thr) {
            size_t room = j >= 1 + 3 * STEP_GAP ? j - 1 - 3 * STEP_GAP + 1 : 0;
            if (room < m)
                m = room;
            break;
        }
    }
    if (k + 1 < STEP_GAP + m)
        m = k + 1 > STEP_GAP ? k + 1 - STEP_GAP : 0;
    const size_t na = m, nb = m;
    for (size_t j = 0; j < m; j++) {
        a[j] = xs[k - STEP_GAP - j];
        b[j] = xs[k + 1 + STEP_GAP + j];
    }
    if (m < min_m)
        return 0;
    sort_small_pair(a, b, m);
    *pre = median_sorted(a, na);
    *post = median_sorted(b, nb);
    *noise = mid_noise(a, na, *pre, b, nb, *post);
    return 1;
}

/* append t to the growing edge list */
static int push_edge(double **out, size_t *cnt, size_t *cap, double t)
{
    if (*cnt == *cap) {
        size_t nc = *cap ? 2 * *cap : 1024;
        double *p = realloc(*out, nc * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        *out = p;
        *cap = nc;
    }
    (*out)[(*cnt)++] = t;
    return GB_OK;
}

/* The index j in [k - STEP_GAP, k + STEP_GAP] nearest k where xs crosses lt upwards
 * between j and j + 1; SIZE_MAX when none. */
static size_t crossing_near(const double *xs, size_t n, size_t k, double lt)
{
    for (size_t d = 0; d <= STEP_GAP; d++) {
        if (k + d + 1 < n && xs[k + d] < lt && xs[k + d + 1] >= lt)
            return k + d;
        if (d > 0 && k >= d && xs[k - d] < lt && xs[k - d + 1] >= lt)
            return k - d;
    }
    return SIZE_MAX;
}

/* The first k in [k0, end) with x[k] < v, or end (a search the compiler cannot
 * vectorise by itself: it exits early; SSE2 compares four samples at a time) */
static size_t next_below(const double *x, size_t k0, size_t end, double v)
{
    size_t k = k0;
#if defined(__SSE2__)
    const __m128d vv = _mm_set1_pd(v);
    for (; k + 4 <= end; k += 4) {
        int m = _mm_movemask_pd(_mm_cmplt_pd(_mm_loadu_pd(x + k), vv)) |
                _mm_movemask_pd(_mm_cmplt_pd(_mm_loadu_pd(x + k + 2), vv)) << 2;
        if (m != 0)
            return k + (size_t)__builtin_ctz((unsigned)m);
    }
#endif
    for (; k < end; k++)
        if (x[k] < v)
            return k;
    return end;
}

/* The first k in [k0, end) with x[k] < v <= x[k + 1] (x[end] readable), or end */
static size_t next_crossing(const double *x, size_t k0, size_t end, double v)
{
    size_t k = k0;
#if defined(__SSE2__)
    const __m128d vv = _mm_set1_pd(v);
    for (; k + 4 <= end; k += 4) {
        __m128d a0 = _mm_loadu_pd(x + k), a1 = _mm_loadu_pd(x + k + 2);
        __m128d b0 = _mm_loadu_pd(x + k + 1), b1 = _mm_loadu_pd(x + k + 3);
        int m = _mm_movemask_pd(_mm_and_pd(_mm_cmplt_pd(a0, vv), _mm_cmpge_pd(b0, vv))) |
                _mm_movemask_pd(_mm_and_pd(_mm_cmplt_pd(a1, vv), _mm_cmpge_pd(b1, vv))) << 2;
        if (m != 0)
            return k + (size_t)__builtin_ctz((unsigned)m);
    }
#endif
    for (; k < end; k++)
        if (x[k] < v && x[k + 1] >= v)
            return k;
    return end;
}

/* The automatic threshold where the samples hold no two levels (an AC coupling whose
 * time constant is short against the pulses: spikes that decay to a baseline, levels
 * that wander with the duty cycle and the speed): every rise of more than `jump`
 * across 5 samples is a candidate; at its steepest point, its own levels (the
 * medians of 3 to STEP_WIN samples on each side, step_levels: short pulses must be
 * found too) must differ by at least `jump` and by 10 times their noise, and the edge is the crossing of their midpoint,
 * refined like any other. A one-sample spike is not a step (its level does not hold),
 * so it is not an edge. */
static int detect_steps(const double *xs, size_t n, double fs, double jump, const kernel *kn,
                        size_t N, double **out, size_t *cnt, size_t *cap)
{
    size_t k = 2;
    /* re-armed once the signal has gone back below the last step's midpoint by a
     * quarter of that step (the hysteresis of a step, in its own levels) */
    int armed = 1;
    double rearm = 0.0;
    while (k + 3 < n) {
        if (!armed && xs[k] < rearm)
            armed = 1;
        double jk = xs[k + 3] - xs[k - 2];
        if (!armed || !(jk > jump)) {
            k++;
            continue;
        }
        size_t best = k, e = k + 1;
        for (; e + 3 < n && xs[e + 3] - xs[e - 2] > jump; e++)
            if (xs[e + 3] - xs[e - 2] > jk) {
                jk = xs[e + 3] - xs[e - 2];
                best = e;
            }
        k = e;
        const double lt0 = 0.5 * (xs[best + 3] + xs[best - 2]);
        size_t k0 = crossing_near(xs, n, best, lt0);
        double pre, post, noise;
        if (k0 == SIZE_MAX || !step_levels(xs, n, k0, lt0, 3, &pre, &post, &noise) ||
            !(post - pre >= jump) || !(post - pre > 10.0 * noise))
            continue;
        const double lt = 0.5 * (pre + post);
        size_t kc = crossing_near(xs, n, k0, lt);
        if (kc == SIZE_MAX)
            continue;
        double u = (lt - xs[kc]) / (xs[kc + 1] - xs[kc]);
        if (kn != NULL) {
            if (kc + 1 < N || kc + N >= n)
                continue;
            u = refine_sinc(kn, xs, kc, lt, u);
        }
        double te = ((double)kc + u) / fs;
        if (*cnt > 0 && !(te > (*out)[*cnt - 1]))
            continue;
        int rc = push_edge(out, cnt, cap, te);
        if (rc != GB_OK)
            return rc;
        armed = 0;
        rearm = lt - 0.25 * (post - pre);
        if (k < kc + 1)
            k = kc + 1;
    }
    return GB_OK;
}

/* gb_edges_detect's automatic threshold on a channel without two distinct levels:
 * detect_steps with a jump of 0.3 of the robust range (the 0.1 % to 99.9 % quantiles:
 * a step of the pulse height H is at least half of it, the range of an AC-coupled
 * train at most 2 H). Fewer than 2 steps: the level detector's refusal stands. */
static int detect_by_steps(const double *x, size_t n, double fs, const gb_edge_options *opt,
                           double range, const char *why, double **times, size_t *count)
{
    const int sinc = opt->method == GB_EDGE_SINC;
    const kernel *kn = sinc ? kernel_get(opt->sinc_half_width) : NULL;
    if (sinc && kn == NULL)
        return gb_error_code();
    const double s = opt->polarity == GB_EDGE_RISING ? 1.0 : -1.0;
    double *xs = malloc(n * sizeof *xs), *out = NULL;
    size_t cnt = 0, cap = 0;
    if (xs == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        xs[i] = s * x[i];
    int rc = detect_steps(xs, n, fs, 0.3 * range, kn, sinc ? (size_t)opt->sinc_half_width : 0,
                          &out, &cnt, &cap);
    free(xs);
    if (rc == GB_OK && cnt < 2)
        rc = gb_error_set(GB_EDATA, "%s", why);
    if (rc != GB_OK) {
        free(out);
        return rc;
    }
    *times = out;
    *count = cnt;
    return GB_OK;
}

/* The crossing detector's constants and its state along the samples, so that it runs
 * over the whole channel at once or window by window with the same bits. */
typedef struct scan {
    int automatic, sinc;
    const kernel *kn;
    size_t N;
    double fs, sthr, arm, span, move;
    int armed;
    size_t slow;          /* crossings that are drifts of the level, not steps */
    size_t prev_k;        /* the last edge's crossing (a sample index of the channel) */
    int prev_whole;       /*   and whether its step was whole */
    double *out;
    size_t cnt, cap;
} scan;

/* One crossing as the detector times it, before it is kept or dropped. */
typedef struct crossing {
    size_t k;             /* the crossing of the threshold (an index of the window) */
    double te;            /* its edge time, s */
    int whole, slow, fits; /* its step's windows whole; a drift; the kernel fitted */
} crossing;

/* The crossing at xs[k] -> xs[k + 1] timed: its own step's midpoint (automatic
 * threshold), the linear crossing, then the band-limited one. Reads xs only: the
 * crossings of a window are timed on any number of threads with the same bits. */
static void time_crossing(const scan *sc, const double *xs, size_t wn, size_t g0, crossing *cr)
{
    const size_t k = cr->k;
    const double sthr = sc->sthr;
    size_t kc = k;
    double cthr = sthr;
    int whole = 1;
    cr->slow = 0;
    if (sc->automatic) {
        double pre, post, noise;
        /* whole windows only: shorter ones hold the neighbours' ringing */
        whole = step_levels(xs, wn, k, sthr, STEP_WIN, &pre, &post, &noise);
        if (whole && post - pre < 0.5 * sc->span && xs[k + 1] - xs[k] < 0.25 * sc->span) {
            /* the level itself drifts across the threshold (a coupled level that
             * droops through it), or a slow edge: counted, decided below (a
             * one-sample spike crosses fast: it stays, an extra edge for the pulse
             * check) */
            cr->slow = 1;
        } else if (whole && fabs(0.5 * (pre + post) - sthr) > sc->move + 4.0 * noise) {
            const double lt = 0.5 * (pre + post);
            size_t j = crossing_near(xs, wn, k, lt);
            if (j != SIZE_MAX) {
                kc = j;
                cthr = lt;
            }
        }
    }
    cr->whole = whole;
    cr->fits = 1;
    double u = (cthr - xs[kc]) / (xs[kc + 1] - xs[kc]);
    if (sc->sinc) {
        if (kc + 1 < sc->N || kc + sc->N >= wn) {
            cr->fits = 0;   /* the kernel does not fit: no band-limited reconstruction */
            return;
        }
        u = refine_sinc(sc->kn, xs, kc, cthr, u);
    }
    cr->te = ((double)(kc + g0) + u) / sc->fs;
}

/* Crossings timed on several threads from this many on (fewer: not worth the threads),
 * TIMING_BLOCK at a time */
enum { PARALLEL_CROSSINGS = 256, TIMING_BLOCK = 128 };

typedef struct timing_job {
    const scan *sc;
    const double *xs;
    size_t wn, g0;
    crossing *cr;
    size_t nc;
} timing_job;

static void time_block(void *ctx, size_t b, int t)
{
    (void)t;
    const timing_job *j = ctx;
    const size_t i1 = (b + 1) * TIMING_BLOCK < j->nc ? (b + 1) * TIMING_BLOCK : j->nc;
    for (size_t i = b * TIMING_BLOCK; i < i1; i++)
        time_crossing(j->sc, j->xs, j->wn, j->g0, &j->cr[i]);
}

/* Crossings k in [kb, ke) (indices of the channel) on xs[wn] = s * x[g0, g0 + wn):
 * every sample the detector reads for k lies in the window (the caller's margins;
 * at the channel's own ends the window's ends are the channel's). Three passes: the
 * crossings (the hysteresis' state from one to the next), their times (each on its
 * own samples: in parallel, gb_threads()), and which of them are edges (each against
 * the edges kept before it). */
/* The crossings of xs[k0, end) in order, from the hysteresis' state L->armed (updated
 * to the state at end) appended to L. */
typedef struct cross_list {
    size_t *k;
    size_t n, cap;
    int armed, oom;
} cross_list;

static void cross_push(cross_list *L, size_t k)
{
    if (L->n == L->cap) {
        size_t ncap = L->cap ? 2 * L->cap : 1024;
        size_t *p = realloc(L->k, ncap * sizeof *p);
        if (p == NULL) {
            L->oom = 1;
            return;
        }
        L->k = p;
        L->cap = ncap;
    }
    L->k[L->n++] = k;
}

static void search_range(const double *xs, size_t k0, size_t end, double arm, double sthr, cross_list *L)
{
    for (size_t k = k0; k < end && !L->oom; k++) {
        /* the state between edges, by a search each: disarmed, nothing happens until a
         * sample below `arm`, which arms (and may itself start a crossing); armed,
         * until the next crossing of sthr */
        if (!L->armed) {
            k = next_below(xs, k, end, arm);
            if (k >= end)
                break;
            L->armed = 1;
        }
        k = next_crossing(xs, k, end, sthr);
        if (k >= end)
            break;
        L->armed = 0;
        cross_push(L, k);
    }
}

/* The search on several threads: segment s (of at least SEARCH_SEGMENT samples) is
 * searched from the disarmed state, then joined in order. Entered armed, a segment's
 * first crossing is the first crossing of the threshold in it (k1); from k1 + 1 on both
 * states are disarmed (the armed search crossed at k1; the disarmed one either crossed
 * at k1 too or never armed before it), so its crossings after k1 are the true ones; a
 * segment without such a crossing holds none and leaves the state armed. The same
 * crossings as one search over the whole. */
enum { SEARCH_SEGMENT = 1 << 17, SEARCH_MAX_SEGMENTS = 16 };

typedef struct search_job {
    const double *xs;
    size_t k0, end, nseg;
    double arm, sthr;
    cross_list L[SEARCH_MAX_SEGMENTS];
} search_job;

static size_t segment_start(const search_job *j, size_t s)
{
    return j->k0 + (j->end - j->k0) * s / j->nseg;
}

static void search_segment(void *ctx, size_t s, int t)
{
    (void)t;
    search_job *j = ctx;
    search_range(j->xs, segment_start(j, s), segment_start(j, s + 1), j->arm, j->sthr, &j->L[s]);
}

/* every crossing of xs[k0, end) into L (from the state L->armed) */
static void search_crossings(const double *xs, size_t k0, size_t end, double arm, double sthr, cross_list *L)
{
    int nt = gb_threads();
    size_t nseg = end > k0 ? (end - k0) / SEARCH_SEGMENT : 0;
    if (nseg > (size_t)nt)
        nseg = (size_t)nt;
    if (nseg > SEARCH_MAX_SEGMENTS)
        nseg = SEARCH_MAX_SEGMENTS;
    if (nseg < 2) {
        search_range(xs, k0, end, arm, sthr, L);
        return;
    }
    search_job *j = calloc(1, sizeof *j);
    if (j == NULL) {
        search_range(xs, k0, end, arm, sthr, L);
        return;
    }
    *j = (search_job){ .xs = xs, .k0 = k0, .end = end, .nseg = nseg, .arm = arm, .sthr = sthr };
    j->L[0].armed = L->armed;   /* the first segment from the true state */
    gb_parallel_for(nseg, (int)nseg, search_segment, j);
    int armed = L->armed;
    for (size_t s = 0; s < nseg && !L->oom; s++) {
        const cross_list *S = &j->L[s];
        L->oom |= S->oom;
        size_t from = 0;
        if (s > 0 && armed) {
            const size_t a = segment_start(j, s), b = segment_start(j, s + 1);
            const size_t k1 = next_crossing(xs, a, b, sthr);
            if (k1 >= b)
                continue;   /* none in it: still armed */
            cross_push(L, k1);
            while (from < S->n && S->k[from] <= k1)
                from++;
        }
        for (size_t i = from; i < S->n; i++)
            cross_push(L, S->k[i]);
        armed = S->armed;
    }
    L->armed = armed;
    for (size_t s = 0; s < nseg; s++)
        free(j->L[s].k);
    free(j);
}

static int scan_range(scan *sc, const double *xs, size_t wn, size_t g0, size_t kb, size_t ke)
{
    const double sthr = sc->sthr, arm = sc->arm;
    const size_t end = ke - g0;
    cross_list L = { .armed = sc->armed };
    search_crossings(xs, kb - g0, end, arm, sthr, &L);
    sc->armed = L.armed;
    const size_t nc = L.n;
    crossing *cr = L.oom ? NULL : malloc((nc > 0 ? nc : 1) * sizeof *cr);
    if (cr == NULL) {
        free(L.k);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < nc; i++)
        cr[i].k = L.k[i];
    free(L.k);
    const int nt = nc >= PARALLEL_CROSSINGS ? gb_threads() : 1;
    if (nt > 1) {
        timing_job job = { sc, xs, wn, g0, cr, nc };
        gb_parallel_for((nc + TIMING_BLOCK - 1) / TIMING_BLOCK, nt, time_block, &job);
    } else {
        for (size_t i = 0; i < nc; i++)
            time_crossing(sc, xs, wn, g0, &cr[i]);
    }
    int rc = GB_OK;
    for (size_t i = 0; i < nc; i++) {
        const size_t kg = cr[i].k + g0;
        const int whole = cr[i].whole;
        sc->slow += (size_t)cr[i].slow;
        if (!cr[i].fits)
            continue;
        const double te = cr[i].te;
        double *out = sc->out;
        const size_t cnt = sc->cnt;
        if (sc->automatic && whole && !sc->prev_whole && cnt > 0 && kg - sc->prev_k <= 2 * STEP_GAP &&
            (cnt == 1 || te > out[cnt - 2])) {
            /* the last crossing was the ringing just before this step (a threshold that
             * sits on a level: AC coupling), re-armed by it: this step replaces it */
            out[cnt - 1] = te;
            sc->prev_k = kg;
            sc->prev_whole = 1;
            continue;
        }
        if (cnt > 0 && (!(te > out[cnt - 1]) || (sc->automatic && te - out[cnt - 1] < 1.0 / sc->fs)))
            continue;   /* a step re-timed onto the previous edge: not a new edge */
        if ((rc = push_edge(&sc->out, &sc->cnt, &sc->cap, te)) != GB_OK)
            break;
        sc->prev_k = kg;
        sc->prev_whole = whole;
    }
    free(cr);
    return rc;
}

static int check_edge_options(double fs, const gb_edge_options *opt)
{
    if (!(fs > 0.0) || !isfinite(fs))
        return gb_error_set(GB_EINVAL, "sample rate must be finite and > 0, not %g", fs);
    if (!(opt->hysteresis >= 0.0 && opt->hysteresis < 0.5))
        return gb_error_set(GB_EINVAL, "hysteresis must be in [0, 0.5) of the pulse span, not %g",
                            opt->hysteresis);
    if (opt->polarity != GB_EDGE_RISING && opt->polarity != GB_EDGE_FALLING)
        return gb_error_set(GB_EINVAL, "unknown edge polarity %d", (int)opt->polarity);
    if (opt->method != GB_EDGE_SINC && opt->method != GB_EDGE_LINEAR)
        return gb_error_set(GB_EINVAL, "unknown edge method %d", (int)opt->method);
    if (opt->method == GB_EDGE_SINC && (opt->sinc_half_width < 4 || opt->sinc_half_width > 64))
        return gb_error_set(GB_EINVAL, "sinc half-width must be in [4, 64] taps, not %d",
                            opt->sinc_half_width);
    if (!isnan(opt->threshold) && !isfinite(opt->threshold))
        return gb_error_set(GB_EINVAL, "threshold must be finite or NAN (automatic)");
    return GB_OK;
}

/* The scan's constants from the levels; GB_OK or the kernel's error. */
static int scan_init(scan *sc, double fs, const gb_edge_options *opt, const levels *lv)
{
    memset(sc, 0, sizeof *sc);
    sc->automatic = isnan(opt->threshold);
    const double thr = sc->automatic ? 0.5 * (lv->low + lv->high) : opt->threshold;
    sc->span = fmax(0.0, lv->high - lv->low);
    const double hs = opt->hysteresis * sc->span;
    /* automatic threshold: a step whose own midpoint lies further than 0.5 % of the
     * span plus four times that midpoint's noise from the threshold (levels that droop
     * or wander: AC coupling) is timed at its midpoint */
    sc->move = 0.005 * sc->span;
    /* work on the rising edges of s * x: a falling edge of x is a rising edge of -x */
    const double s = opt->polarity == GB_EDGE_RISING ? 1.0 : -1.0;
    sc->sthr = s * thr;
    sc->arm = sc->sthr - hs;
    sc->fs = fs;
    sc->sinc = opt->method == GB_EDGE_SINC;
    sc->kn = sc->sinc ? kernel_get(opt->sinc_half_width) : NULL;
    if (sc->sinc && sc->kn == NULL)
        return gb_error_code();
    sc->N = sc->sinc ? (size_t)opt->sinc_half_width : 0;
    sc->prev_whole = 1;
    return GB_OK;
}

static int no_edge(const gb_edge_options *opt, const levels *lv)
{
    const double thr = isnan(opt->threshold) ? 0.5 * (lv->low + lv->high) : opt->threshold;
    return gb_error_set(GB_EDATA, "no %s edge crosses the threshold %g (the pulse levels are "
                        "%g and %g; docs/tach.md)", opt->polarity == GB_EDGE_RISING ? "rising" : "falling",
                        thr, lv->low, lv->high);
}

int gb_edges_detect(const double *x, size_t n, double fs, const gb_edge_options *opt,
                    double **times, size_t *count)
{
    if (times == NULL || count == NULL || opt == NULL)
        return gb_error_set(GB_EINVAL, "gb_edges_detect: NULL argument");
    *times = NULL;
    *count = 0;
    if (!(fs > 0.0) || !isfinite(fs))
        return gb_error_set(GB_EINVAL, "sample rate must be finite and > 0, not %g", fs);
    if (x == NULL && n > 0)
        return gb_error_set(GB_EINVAL, "gb_edges_detect: NULL samples");
    int rc = check_edge_options(fs, opt);
    if (rc != GB_OK)
        return rc;
    const int automatic = isnan(opt->threshold);
    levels lv;
    double range = 0.0;
    int indistinct = 0;
    rc = automatic ? estimate_levels(x, n, &lv, &range, &indistinct)
                   : levels_about(x, n, opt->threshold, &lv);
    if (rc != GB_OK && !indistinct)
        return rc;
    gb_trace_mark("tach levels");
    if (indistinct) {
        char why[512];
        snprintf(why, sizeof why, "%s", gb_error_message());
        return detect_by_steps(x, n, fs, opt, range, why, times, count);
    }
    scan sc;
    if ((rc = scan_init(&sc, fs, opt, &lv)) != GB_OK)
        return rc;
    double *neg = NULL;
    const double *xs = x;
    if (opt->polarity != GB_EDGE_RISING) {
        if ((neg = malloc(n * sizeof *neg)) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        for (size_t i = 0; i < n; i++)
            neg[i] = -x[i];
        xs = neg;
    }
    if ((rc = scan_range(&sc, xs, n, 0, 0, n > 0 ? n - 1 : 0)) != GB_OK)
        goto done;
    gb_trace_mark("tach edges");
    if (sc.slow > 0) {
        /* crossings that are no steps: levels that drift through the threshold (AC
         * coupling) or edges slower than the level windows. The steps, each timed at
         * its own midpoint, replace them when they account for every other crossing
         * (drifts); otherwise (slow edges: no steps at all) the crossings stand. */
        double *st = NULL;
        size_t ns = 0;
        rc = detect_by_steps(x, n, fs, opt, range, "", &st, &ns);
        if (rc == GB_ENOMEM)
            goto done;
        if (rc == GB_OK && ns + sc.slow >= sc.cnt) {
            free(sc.out);
            sc.out = st;
            sc.cnt = ns;
            sc.cap = ns;
        } else {
            free(st);
        }
    }
    if (sc.cnt == 0) {
        rc = no_edge(opt, &lv);
        goto done;
    }
    *times = sc.out;
    *count = sc.cnt;
    sc.out = NULL;
    rc = GB_OK;
done:
    free(sc.out);
    free(neg);
    return rc;
}

/* Window by window: the crossings of [kb, ke) read the samples MARGIN either side (the
 * level windows, the crossing search and the sinc kernel reach at most 3 + 17 + 64). */
enum { SCAN_STEP = 65536, SCAN_MARGIN = 256 };

int gb_edges_detect_source(const gb_sample_source *src, size_t i0, size_t n, double fs,
                           const gb_edge_options *opt, double **times, size_t *count, int *whole)
{
    if (times == NULL || count == NULL || opt == NULL || src == NULL || whole == NULL ||
        i0 > src->length || n > src->length - i0)
        return gb_error_set(GB_EINVAL, "gb_edges_detect_source: bad argument");
    *times = NULL;
    *count = 0;
    *whole = 0;
    int rc = check_edge_options(fs, opt);
    if (rc != GB_OK)
        return rc;
    const walker w = { .src = src, .i0 = i0, .n = n };
    levels lv;
    double range = 0.0;
    int indistinct = 0;
    rc = isnan(opt->threshold) ? estimate_levels_walk(&w, &lv, &range, &indistinct)
                               : levels_about_walk(&w, opt->threshold, &lv);
    if (indistinct) {
        *whole = 1;   /* the step detector of AC-coupled pulses reads the channel whole */
        return GB_OK;
    }
    if (rc != GB_OK)
        return rc;
    scan sc;
    if ((rc = scan_init(&sc, fs, opt, &lv)) != GB_OK)
        return rc;
    const int neg = opt->polarity != GB_EDGE_RISING;
    double *buf = neg ? malloc((SCAN_STEP + 2 * SCAN_MARGIN) * sizeof *buf) : NULL;
    if (neg && buf == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    const size_t kend = n > 0 ? n - 1 : 0;
    for (size_t kb = 0; rc == GB_OK && kb < kend; kb += SCAN_STEP) {
        const size_t ke = kend - kb < SCAN_STEP ? kend : kb + SCAN_STEP;
        const size_t w0 = kb > SCAN_MARGIN ? kb - SCAN_MARGIN : 0;
        const size_t w1 = n - ke > SCAN_MARGIN ? ke + SCAN_MARGIN : n;
        const double *p = gb_sample_window(src, i0 + w0, i0 + w1);
        if (p == NULL) {
            rc = gb_error_code();
            break;
        }
        if (neg) {
            for (size_t i = 0; i < w1 - w0; i++)
                buf[i] = -p[i];
            p = buf;
        }
        rc = scan_range(&sc, p, w1 - w0, w0, kb, ke);
    }
    free(buf);
    if (rc == GB_OK && sc.slow > 0) {
        /* drifting levels: the step detector decides, over the whole channel */
        free(sc.out);
        *whole = 1;
        return GB_OK;
    }
    if (rc == GB_OK && sc.cnt == 0)
        rc = no_edge(opt, &lv);
    if (rc != GB_OK) {
        free(sc.out);
        return rc;
    }
    *times = sc.out;
    *count = sc.cnt;
    return GB_OK;
}
