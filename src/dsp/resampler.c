/* The angle-domain resampler (docs/angle.md): a channel sampled uniformly in time is
 * low-passed (linear-phase Kaiser FIR, zero delay) and read at the times of uniform
 * shaft angles. Both steps are band-limited, so order amplitudes keep to 1e-5 where
 * linear interpolation loses 0.4 % and more at high orders.
 *
 * How: one FFT overlap-save pass evaluates the filtered signal y at the samples AND
 * halfway between them (two polyphase branches of one continuous kernel, sharing the
 * forward FFT), i.e. y upsampled by 2. Without a cut-off (the chain's case) the first
 * branch is the samples themselves and only the second goes through the FFTs, as a
 * real signal in complex transforms of half the block (identity_block). On that 2x grid the signal occupies at most a
 * quarter of the rate, so a short 16-tap Kaiser-windowed sinc (weights from a table
 * with linear interpolation between 512 phases) reconstructs y at any time to 2e-5
 * of its amplitude.
 * The pass streams block by block: memory is O(FFT size), not O(record).
 *
 * Precision: the block's FFTs, the 2x grid and the interpolation run in single
 * precision (twice the SIMD width of double: the resampler is most of the chain's
 * time) on the signal minus an offset, the block's first output sample taken in double
 * and added back in double. So rounding costs 6e-8 of the signal's excursion about
 * that offset within a block (0.16 s at 25.6 kHz), not of its absolute level: a
 * 200 N bearing force keeps its 1e-3 N ripple to 5e-10 N (tested), a constant stays
 * exact, and the error stays far below the interpolation's 2e-5 of the amplitude. The
 * TSA is summed in double. */
#include "gearbench/dsp.h"
#include "gearbench/error.h"
#include "dsp_internal.h"


#include "fftw_plan.h"
#include <complex.h>
#include <math.h>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum {
    INTERP_HALF = 8,              /* taps each side of the 2x-grid interpolator */
    INTERP_TAPS = 2 * INTERP_HALF,
    PHASE_BITS = 9,
    INTERP_PHASES = 1 << PHASE_BITS, /* table rows between two 2x-grid samples */
    MAX_RADIUS = 16384,           /* longest anti-alias filter: 2 * 16384 taps */
    BATCH = 64,                   /* queries interpolated together */
    QCHUNK = 4096                 /* filled query times at a time (32 KiB) */
};

#define AA_ATTEN_DB 100.0         /* stop-band attenuation of the anti-alias filter */
#define INTERP_BETA 10.5          /* Kaiser beta of the 2x-grid interpolator */
#define NOFILTER_PASS 0.45        /* without anti-aliasing: flat to 0.45 fs ...     */
#define NOFILTER_STOP 0.55        /* ... and the 2x images above 0.55 fs rejected    */

/* A query's kernel position and phase, planned for one batch at a time */
typedef struct query {
    uint32_t base;  /* first 2x-grid sample of the kernel, from gb_resampler.base0 */
    uint32_t frac;  /* position between 2x-grid samples in units of 2^-32: the top
                       PHASE_BITS bits are the table row, the rest the lerp weight */
} query;

struct gb_resampler {
    double fs;
    size_t n_in, n_out;
    const double *t_query; /* the caller's, kept until destroy; NULL when filled */
    gb_query_fill fill;    /* else the times come from fill, QCHUNK at a time, into */
    void *fill_ctx;
    double *win;           /* win[win_n]: the times of queries win_lo .. */
    size_t win_lo, win_n;
    double rate2, origin;  /* 2 fs; the 2x-grid index of q.base = 0 (base0 + HALF - 1) */
    query qb[BATCH];       /* one batch of queries, planned as the batch is reached */
    int identity0;         /* the 0-phase branch is the identity (no anti-aliasing): the
                              block's input is that branch, and branch 1 alone goes
                              through the FFTs, as a real signal in half-size complex
                              transforms (identity_block) */
    int source_failed;     /* run: a source's window failed (its own error, not a sample's) */
    size_t radius;         /* filter support radius R (input samples) */
    size_t nfft, hop;      /* FFT size N and valid outputs per block M = N - 2R */
    int64_t s_first;       /* first input sample of the first block's output */
    int64_t base0;         /* 2x-grid origin of query.base */
    float *xin;            /* [N]: the block's input minus its offset */
    fftwf_complex *X, *H0, *H1; /* [N/2 + 1]: its spectrum, the branches' (H0 real) */
    fftwf_complex *Z, *W;  /* [N]: both branches in one spectrum; W only for planning
                              (the inverse writes into each lane) */
    fftwf_plan fwd, inv;   /* r2c xin -> X; c2c backward Z -> W */
    fftwf_plan fwd_half, inv_half; /* identity0: c2c of N/2 points, xin (as N/2 complex)
                              -> X and Z -> W (see identity_block) */
    fftwf_complex *fg;     /* identity0: [N]: F[N/2] then G[N/2] (see identity_block) */
    void (*fg_apply)(const fftwf_complex *, const fftwf_complex *, const fftwf_complex *,
                     fftwf_complex *, size_t);
    struct lane *lane1;    /* the single-channel calls' 2x grid */
    float *lane1_mem;
    const float *table;    /* [(INTERP_PHASES) rows][2 * INTERP_TAPS]: weights, deltas
                              (shared by every resampler, see interp_table) */
    struct batch *bt;      /* the interpolation's batch of lerped weights */
    void (*dots_many)(const query *, size_t, int64_t, const float *, struct batch *,
                      const struct lane *, size_t, double *const *, size_t, size_t);
    void (*spectra)(const fftwf_complex *, const fftwf_complex *, const fftwf_complex *,
                    fftwf_complex *, size_t);
};

/* One channel's 2x grid of the low-passed signal: u[0..C) carried from the previous
 * block, then the block's 2M samples, all relative to `offset` (double). The block's
 * complex inverse FFT writes straight into the lane, at out = u + C - 2R (its first R
 * pairs and its last R pairs, outside the block's valid part, land on the carried
 * samples, restored after it, and on a tail kept for them): out has the alignment of
 * the plan's own output array, as FFTW's new-array execute requires. */
typedef struct lane {
    float *u;       /* [C + 2M] */
    float *out;     /* [2N]: where the inverse FFT writes */
    double offset;
} lane;

double gb_resampler_cutoff(size_t samples_per_rev, double min_rev_per_s)
{
    if (!(min_rev_per_s > 0.0) || !isfinite(min_rev_per_s))
        return 0.0;
    return 0.45 * (double)samples_per_rev * min_rev_per_s;
}

/* The filter design for a cut-off: pass/stop edges as fractions of fs and the
 * Kaiser support radius (input samples). Shared by create and margin so that the
 * chain's margin always matches the filter that will be built. */
typedef struct design {
    int antialias;     /* 0: the band-limited interpolation alone */
    double pass, stop; /* fractions of fs */
    double beta;
    size_t radius;     /* R: kernel nonzero for |tau| < R */
} design;

static int design_filter(double fs, double cutoff_hz, design *d)
{
    if (!(fs > 0.0) || !isfinite(fs))
        return gb_error_set(GB_EINVAL, "resampler: sample rate %g Hz is not positive", fs);
    if (isnan(cutoff_hz))
        return gb_error_set(GB_EINVAL, "resampler: cut-off is NaN");
    double fc = cutoff_hz / fs;
    const double atten = AA_ATTEN_DB;
    /* A cut-off at or above 0.45 fs puts S/2 orders at or above Nyquist: nothing in the
     * sampled signal can alias, so only the interpolation is band-limited. */
    if (!(cutoff_hz > 0.0) || fc >= NOFILTER_PASS) {
        d->antialias = 0;
        d->pass = NOFILTER_PASS;
        d->stop = NOFILTER_STOP;
    } else {
        /* stop edge = cut-off / 0.9: S/2 orders at the lowest speed for the
         * cut-off of gb_resampler_cutoff. */
        d->antialias = 1;
        d->pass = fc;
        d->stop = fc / 0.9;
    }
    d->beta = 0.1102 * (atten - 8.7);
    double width = d->stop - d->pass;
    double taps = (atten - 7.95) / (2.285 * 2.0 * M_PI * width);
    double radius = ceil(0.5 * taps) + 1.0;
    if (radius > MAX_RADIUS) {
        /* Keep the stop edge (no aliasing), give up pass band at the top instead. */
        radius = MAX_RADIUS;
        width = (atten - 7.95) / (2.285 * 2.0 * M_PI * (2.0 * (radius - 1.0)));
        d->pass = d->stop - width;
        if (d->pass <= 0.1 * d->stop)
            return gb_error_set(GB_EINVAL,
                                "resampler: cut-off %g Hz is too low for a sample rate of %g Hz",
                                cutoff_hz, fs);
    }
    d->radius = (size_t)radius;
    return GB_OK;
}

double gb_resampler_margin(double fs, double cutoff_hz)
{
    design d = { 0 };
    if (design_filter(fs, cutoff_hz, &d) != GB_OK)
        return NAN;
    /* filter support plus the interpolator's, plus one sample for rounding */
    return ((double)d.radius + 0.5 * INTERP_HALF + 1.0) / fs;
}

static size_t next_pow2(size_t n)
{
    size_t p = 1;
    while (p < n)
        p <<= 1;
    return p;
}

/* The continuous prototype: a low-pass centred between the pass and stop edges. */
static double prototype(const design *d, double tau)
{
    double fc = 0.5 * (d->pass + d->stop);
    return 2.0 * fc * gb_sinc(2.0 * fc * tau) * gb_kaiser(tau, (double)d->radius, d->beta);
}

/* Fill H with the spectrum (scaled by 1/N for FFTW's unnormalised c2r) of the branch
 * kernel h[j] = prototype(j + offset), placed at zero phase (j mod N). The taps are
 * summed in double and rounded once to float. */
static void branch_spectrum(const design *d, double offset, size_t nfft, float *tmp,
                            fftwf_complex *H, fftwf_plan fwd)
{
    memset(tmp, 0, nfft * sizeof *tmp);
    long r = (long)d->radius;
    double sum = 0.0;
    for (long j = -r; j <= r; j++)
        sum += prototype(d, (double)j + offset);
    /* unit DC gain, whatever the window did */
    double scale = 1.0 / (sum * (double)nfft);
    for (long j = -r; j <= r; j++)
        tmp[(size_t)((j + (long)nfft) % (long)nfft)] += (float)(prototype(d, (double)j + offset) * scale);
    fftwf_execute_dft_r2c(fwd, tmp, H);
}

static void build_table(float *table)
{
    double prev[INTERP_TAPS];
    for (size_t r = 0; r <= INTERP_PHASES; r++) {
        double frac = (double)r / INTERP_PHASES;
        double w[INTERP_TAPS], sum = 0.0;
        for (int j = 0; j < INTERP_TAPS; j++) {
            double tau = (double)(j - (INTERP_HALF - 1)) - frac;
            w[j] = gb_sinc(tau) * gb_kaiser(tau, (double)INTERP_HALF, INTERP_BETA);
            sum += w[j];
        }
        for (int j = 0; j < INTERP_TAPS; j++) {
            w[j] /= sum;
            if (r < INTERP_PHASES)
                table[r * 2 * INTERP_TAPS + (size_t)j] = (float)w[j];
            if (r > 0)
                table[(r - 1) * 2 * INTERP_TAPS + INTERP_TAPS + (size_t)j] = (float)(w[j] - prev[j]);
            prev[j] = w[j];
        }
    }
}

/* The interpolator's table depends on constants only: built once per process (8208
 * Kaiser weights, each a Bessel series: about 1 ms) and shared, read-only, by every
 * resampler (a static array: 64 KiB). */
static float interp_table_mem[INTERP_PHASES * 2 * INTERP_TAPS];
static pthread_once_t interp_table_once = PTHREAD_ONCE_INIT;

static void interp_table_build(void)
{
    build_table(interp_table_mem);
}

static const float *interp_table(void)
{
    pthread_once(&interp_table_once, interp_table_build);
    return interp_table_mem;
}

/* The interpolation runs in batches of queries: the 16 weights of each query (table
 * row + lerp) are formed once into a batch buffer and then applied to every channel,
 * so that the weight work is shared when several channels are resampled together.
 * Explicit vectors, because the compiler may not reorder one scalar sum by itself; the
 * AVX2 twins compute every lane exactly as the SSE2 ones (same pairing, no FMA
 * contraction in ISO C), so both give the same bits. */

typedef struct batch {
    float w[BATCH][INTERP_TAPS]; /* the queries' lerped weights */
    int64_t off[BATCH];          /* first tap, relative to the block's u[0] */
} batch;

#define WEIGHTS_BODY(VEC, WIDTH)                                                         \
    for (size_t b = 0; b < nb; b++) {                                                    \
        const float *w = table + (size_t)(q[b].frac >> (32 - PHASE_BITS)) * 2 * INTERP_TAPS; \
        /* the low 23 bits of frac, exact in a float */                                  \
        const float m = (float)(q[b].frac & ((1u << (32 - PHASE_BITS)) - 1)) *            \
                        (1.0f / (float)(1u << (32 - PHASE_BITS)));                       \
        VEC mu;                                                                          \
        for (int l = 0; l < WIDTH; l++)                                                  \
            mu[l] = m;                                                                   \
        for (int j = 0; j < INTERP_TAPS; j += WIDTH) {                                   \
            VEC wj, dj;                                                                  \
            memcpy(&wj, w + j, sizeof wj);                                               \
            memcpy(&dj, w + INTERP_TAPS + j, sizeof dj);                                 \
            wj += mu * dj;                                                               \
            memcpy(bt->w[b] + j, &wj, sizeof wj);                                        \
        }                                                                                \
        bt->off[b] = (int64_t)q[b].base - grid0;                                         \
    }

/* The batch applied to one channel's 2x grid: y[qi + b] = value (S = 0), or the
 * value summed into y[(qi + b) mod S] (the TSA's sum, in gb_tsa_compute's order).
 * Lane l of the 8 products sums taps l and l + 8; the lanes are then added as
 * ((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7)), in float, and the offset in
 * double. The AVX2 twin does 8 queries at a time with horizontal adds, the same tree. */
static inline void put(double *y, size_t S, size_t qi, size_t *jj, double v)
{
    if (S == 0) {
        y[qi] = v;
    } else {
        y[*jj] += v;
        if (++*jj == S)
            *jj = 0;
    }
}

static inline float dot_one(const float *w, const float *src)
{
    float l[8];
    for (int k = 0; k < 8; k++)
        l[k] = w[k] * src[k] + w[k + 8] * src[k + 8];
    return ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]));
}

static void dots_sse2(const batch *bt, size_t nb, const lane *ln, double *y, size_t qi, size_t S)
{
    size_t jj = S > 0 ? qi % S : 0;
    for (size_t b = 0; b < nb; b++)
        put(y, S, qi + b, &jj, (double)dot_one(bt->w[b], ln->u + bt->off[b]) + ln->offset);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2")))
static void dots_avx2(const batch *bt, size_t nb, const lane *ln, double *y, size_t qi, size_t S)
{
    size_t jj = S > 0 ? qi % S : 0;
    const __m256d off = _mm256_set1_pd(ln->offset);
    size_t b = 0;
    for (; b + 8 <= nb; b += 8) {
        __m256 a[8];
        for (int k = 0; k < 8; k++) {
            const float *src = ln->u + bt->off[b + k], *w = bt->w[b + k];
            __m256 p0 = _mm256_mul_ps(_mm256_loadu_ps(w), _mm256_loadu_ps(src));
            __m256 p1 = _mm256_mul_ps(_mm256_loadu_ps(w + 8), _mm256_loadu_ps(src + 8));
            a[k] = _mm256_add_ps(p0, p1);
        }
        __m256 s01 = _mm256_hadd_ps(a[0], a[1]), s23 = _mm256_hadd_ps(a[2], a[3]);
        __m256 s45 = _mm256_hadd_ps(a[4], a[5]), s67 = _mm256_hadd_ps(a[6], a[7]);
        __m256 t0 = _mm256_hadd_ps(s01, s23), t1 = _mm256_hadd_ps(s45, s67);
        __m256 r = _mm256_add_ps(_mm256_permute2f128_ps(t0, t1, 0x20),
                                 _mm256_permute2f128_ps(t0, t1, 0x31));
        __m256d lo = _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(r)), off);
        __m256d hi = _mm256_add_pd(_mm256_cvtps_pd(_mm256_extractf128_ps(r, 1)), off);
        if (S == 0) {
            _mm256_storeu_pd(y + qi + b, lo);
            _mm256_storeu_pd(y + qi + b + 4, hi);
        } else if (jj + 8 <= S) {
            _mm256_storeu_pd(y + jj, _mm256_add_pd(_mm256_loadu_pd(y + jj), lo));
            _mm256_storeu_pd(y + jj + 4, _mm256_add_pd(_mm256_loadu_pd(y + jj + 4), hi));
            jj += 8;
            if (jj == S)
                jj = 0;
        } else {
            double v[8];
            _mm256_storeu_pd(v, lo);
            _mm256_storeu_pd(v + 4, hi);
            for (int k = 0; k < 8; k++)
                put(y, S, qi + b + (size_t)k, &jj, v[k]);
        }
    }
    for (; b < nb; b++)
        put(y, S, qi + b, &jj, (double)dot_one(bt->w[b], ln->u + bt->off[b]) + ln->offset);
}

#endif

typedef float v4f __attribute__((vector_size(16)));
typedef float v8f __attribute__((vector_size(32)));

static void weights_sse2(const query *q, size_t nb, int64_t grid0, const float *table, batch *bt)
{
    WEIGHTS_BODY(v4f, 4)
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2")))
static void weights_avx2(const query *q, size_t nb, int64_t grid0, const float *table, batch *bt)
{
    WEIGHTS_BODY(v8f, 8)
}
#endif

/* The batch's weights (WEIGHTS_BODY) and dots on every channel of a slot. */
static void dots_many_sse2(const query *q, size_t nb, int64_t grid0, const float *table, batch *bt,
                           const lane *ln, size_t nch, double *const *y, size_t qi, size_t S)
{
    weights_sse2(q, nb, grid0, table, bt);
    for (size_t c = 0; c < nch; c++)
        dots_sse2(bt, nb, &ln[c], y[c], qi, S);
}

#if defined(__x86_64__) && defined(__GNUC__)
/* The same on AVX2 for several channels: four queries at a time, their weights formed
 * in registers (WEIGHTS_BODY's operations: the row plus the lerp weight times the
 * delta, no contraction) and applied to each channel in turn (the weights' store and
 * the reloads for every channel were half of the memory operations per query and
 * channel). Each value is dots_avx2's: the same products, pairs and tree (hadd of hadds
 * gives ((l0 + l1) + (l2 + l3)) in the low half and ((l4 + l5) + (l6 + l7)) in the high
 * one, added as the 8-query tree adds them), the same double offset, the same order of
 * the TSA's sums. One channel: weights_avx2 and dots_avx2. */
__attribute__((target("avx2")))
static inline void lerp_row(const query *q, const float *table, __m256 *lo, __m256 *hi)
{
    const float *w = table + (size_t)(q->frac >> (32 - PHASE_BITS)) * 2 * INTERP_TAPS;
    const __m256 mu = _mm256_set1_ps((float)(q->frac & ((1u << (32 - PHASE_BITS)) - 1)) *
                                     (1.0f / (float)(1u << (32 - PHASE_BITS))));
    *lo = _mm256_add_ps(_mm256_loadu_ps(w), _mm256_mul_ps(mu, _mm256_loadu_ps(w + INTERP_TAPS)));
    *hi = _mm256_add_ps(_mm256_loadu_ps(w + 8), _mm256_mul_ps(mu, _mm256_loadu_ps(w + INTERP_TAPS + 8)));
}

__attribute__((target("avx2")))
static void dots_many_avx2(const query *q, size_t nb, int64_t grid0, const float *table, batch *bt,
                           const lane *ln, size_t nch, double *const *y, size_t qi, size_t S)
{
    if (nch == 1) {
        weights_avx2(q, nb, grid0, table, bt);
        dots_avx2(bt, nb, ln, y[0], qi, S);
        return;
    }
    size_t jj = S > 0 ? qi % S : 0;
    size_t b = 0;
    for (; b + 4 <= nb; b += 4) {
        __m256 w0, w1, w2, w3, w4, w5, w6, w7;
        lerp_row(&q[b], table, &w0, &w1);
        lerp_row(&q[b + 1], table, &w2, &w3);
        lerp_row(&q[b + 2], table, &w4, &w5);
        lerp_row(&q[b + 3], table, &w6, &w7);
        const int64_t o0 = (int64_t)q[b].base - grid0, o1 = (int64_t)q[b + 1].base - grid0;
        const int64_t o2 = (int64_t)q[b + 2].base - grid0, o3 = (int64_t)q[b + 3].base - grid0;
        const int wrap = S > 0 && jj + 4 > S;
        for (size_t c = 0; c < nch; c++) {
            const float *u = ln[c].u;
            __m256 a0 = _mm256_add_ps(_mm256_mul_ps(w0, _mm256_loadu_ps(u + o0)),
                                      _mm256_mul_ps(w1, _mm256_loadu_ps(u + o0 + 8)));
            __m256 a1 = _mm256_add_ps(_mm256_mul_ps(w2, _mm256_loadu_ps(u + o1)),
                                      _mm256_mul_ps(w3, _mm256_loadu_ps(u + o1 + 8)));
            __m256 a2 = _mm256_add_ps(_mm256_mul_ps(w4, _mm256_loadu_ps(u + o2)),
                                      _mm256_mul_ps(w5, _mm256_loadu_ps(u + o2 + 8)));
            __m256 a3 = _mm256_add_ps(_mm256_mul_ps(w6, _mm256_loadu_ps(u + o3)),
                                      _mm256_mul_ps(w7, _mm256_loadu_ps(u + o3 + 8)));
            __m256 t = _mm256_hadd_ps(_mm256_hadd_ps(a0, a1), _mm256_hadd_ps(a2, a3));
            __m128 r = _mm_add_ps(_mm256_castps256_ps128(t), _mm256_extractf128_ps(t, 1));
            __m256d v = _mm256_add_pd(_mm256_cvtps_pd(r), _mm256_set1_pd(ln[c].offset));
            double *yc = y[c];
            if (S == 0) {
                _mm256_storeu_pd(yc + qi + b, v);
            } else if (!wrap) {
                _mm256_storeu_pd(yc + jj, _mm256_add_pd(_mm256_loadu_pd(yc + jj), v));
            } else {
                double vv[4];
                size_t j2 = jj;
                _mm256_storeu_pd(vv, v);
                for (int k = 0; k < 4; k++)
                    put(yc, S, qi + b + (size_t)k, &j2, vv[k]);
            }
        }
        if (S > 0) {
            jj += 4;
            while (jj >= S)
                jj -= S;
        }
    }
    if (b < nb) {
        /* the last queries: their weights through the batch */
        weights_avx2(q + b, nb - b, grid0, table, bt);
        for (size_t k = 0; b + k < nb; k++) {
            for (size_t c = 0; c < nch; c++) {
                size_t j2 = jj;
                put(y[c], S, qi + b + k, &j2, (double)dot_one(bt->w[k], ln[c].u + bt->off[k]) + ln[c].offset);
            }
            if (S > 0 && ++jj == S)
                jj = 0;
        }
    }
}
#endif

/* the identity0 block's spectral step and its F, G (below, with filter_block) */
static void make_fg(gb_resampler *rs);
static void fg_apply_sse2(const fftwf_complex *Zc, const fftwf_complex *F, const fftwf_complex *G,
                          fftwf_complex *Z, size_t half);
#if defined(__x86_64__) && defined(__GNUC__)
static void fg_apply_avx2(const fftwf_complex *Zc, const fftwf_complex *F, const fftwf_complex *G,
                          fftwf_complex *Z, size_t half);
#endif

/* both branches' spectra from the block's (below, with filter_block) */
static void branch_spectra_sse2(const fftwf_complex *X, const fftwf_complex *H0,
                                const fftwf_complex *H1, fftwf_complex *Z, size_t nfft);
#if defined(__x86_64__) && defined(__GNUC__)
static void branch_spectra_avx2(const fftwf_complex *X, const fftwf_complex *H0,
                                const fftwf_complex *H1, fftwf_complex *Z, size_t nfft);
#endif

/* A lane's memory: out sits `lead` floats into it (a multiple of 16: 64 bytes, so that
 * out keeps the alignment of fftwf_malloc'd memory) and holds the FFT's 2N floats; u =
 * out + 2R - C needs lead >= C - 2R. Lanes are 48 floats more than that apart, so that
 * several channels' lanes are not a power of two apart (the same cache sets). */
static size_t lane_lead(const gb_resampler *rs)
{
    const size_t C = 2 * INTERP_TAPS, two_r = 2 * rs->radius;
    return C > two_r ? (C - two_r + 15) / 16 * 16 : 0;
}

static size_t lane_floats(const gb_resampler *rs)
{
    return (lane_lead(rs) + 2 * rs->nfft + 15) / 16 * 16 + 48;
}

/* lanes ln[n] over one zeroed fftwf_malloc'd block (NULL when out of memory) */
static float *lanes_alloc(const gb_resampler *rs, lane *ln, size_t n)
{
    const size_t stride = lane_floats(rs);
    if (n > SIZE_MAX / sizeof(float) / stride)
        return NULL;
    float *mem = fftwf_malloc(n * stride * sizeof *mem);
    if (mem == NULL)
        return NULL;
    memset(mem, 0, n * stride * sizeof *mem);
    for (size_t c = 0; c < n; c++) {
        ln[c].out = mem + c * stride + lane_lead(rs);
        ln[c].u = ln[c].out + 2 * rs->radius - 2 * INTERP_TAPS;
        ln[c].offset = 0.0;
    }
    return mem;
}

void gb_resampler_destroy(gb_resampler *rs)
{
    if (rs == NULL)
        return;
    if (rs->fwd != NULL)
        gb_fftwf_destroy(rs->fwd);
    if (rs->inv != NULL)
        gb_fftwf_destroy(rs->inv);
    gb_fftwf_destroy(rs->fwd_half);
    gb_fftwf_destroy(rs->inv_half);
    fftwf_free(rs->fg);
    fftwf_free(rs->xin);
    fftwf_free(rs->X);
    fftwf_free(rs->Z);
    fftwf_free(rs->W);
    fftwf_free(rs->H0);
    fftwf_free(rs->H1);
    fftwf_free(rs->lane1_mem);
    free(rs->lane1);
    free(rs->bt);
    free(rs->win);
    free(rs);
}

/* q[i] for t_query[i]: the first 2x-grid tap relative to base0 (origin = base0 +
 * INTERP_HALF - 1, a whole number) and the phase in 2^-32 units. Both are whole
 * numbers below 2^32 held exactly in doubles, converted through int32 (which
 * vectorises) by an offset of 2^31; the AVX2 clone gives the same values. Without
 * trapping math (nothing here can trap: every value is in range) GCC vectorises the
 * floors and conversions. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default"), optimize("no-trapping-math")))
#endif
static void plan_queries(const double *t_query, size_t n_out, double rate2, double origin, query *q)
{
    const double two31 = 2147483648.0;
    for (size_t i = 0; i < n_out; i++) {
        double p = t_query[i] * rate2;
        double fl = floor(p);
        double f = floor((p - fl) * 4294967296.0);
        f = f < 4294967295.0 ? f : 4294967295.0;
        q[i].base = (uint32_t)(int32_t)(fl - origin - two31) ^ 0x80000000u;
        q[i].frac = (uint32_t)(int32_t)(f - two31) ^ 0x80000000u;
    }
}

/* 1 when t[n] (n >= 1) ascends within [0, lim]: t[0] >= 0, t[n - 1] <= lim and no
 * step down (a NaN fails every comparison), so every value is finite and in range. One
 * vectorised pass; on 0 the caller's loop finds and names the first fault. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default"), optimize("no-trapping-math")))
#endif
static int queries_ascending_within(const double *t, size_t n, double lim)
{
    int bad = !(t[0] >= 0.0) | !(t[n - 1] <= lim);
    for (size_t i = 1; i < n; i++)
        bad |= !(t[i] >= t[i - 1]);
    return !bad;
}

static gb_resampler *create_core(double fs, size_t n_in, size_t n_out, double t_first,
                                 double t_last, const design *dp);

gb_resampler *gb_resampler_create(double fs, size_t n_in, const double *t_query, size_t n_out,
                                  double cutoff_hz)
{
    design d = { 0 };
    if (design_filter(fs, cutoff_hz, &d) != GB_OK)
        return NULL;
    if (n_in < 4) {
        gb_error_set(GB_EINVAL, "resampler: a signal of %zu samples is too short (need 4)", n_in);
        return NULL;
    }
    if (n_in > (size_t)INT64_MAX / 4) {
        gb_error_set(GB_ENOMEM, "resampler: %zu samples is too many", n_in);
        return NULL;
    }
    if (n_out == 0 || t_query == NULL) {
        gb_error_set(GB_EINVAL, "resampler: no query times");
        return NULL;
    }
    double t_end = (double)(n_in - 1) / fs;
    for (size_t i = queries_ascending_within(t_query, n_out, t_end * (1.0 + 1e-12)) ? n_out : 0;
         i < n_out; i++) {
        double t = t_query[i];
        if (!isfinite(t) || t < 0.0 || t > t_end * (1.0 + 1e-12)) {
            gb_error_set(GB_EINVAL, "resampler: t_query[%zu] = %.9g s is outside the record [0, %.9g] s",
                         i, t, t_end);
            return NULL;
        }
        if (i > 0 && t < t_query[i - 1]) {
            gb_error_set(GB_EINVAL, "resampler: t_query is not ascending at index %zu", i);
            return NULL;
        }
    }
    gb_resampler *rs = create_core(fs, n_in, n_out, t_query[0], t_query[n_out - 1], &d);
    if (rs != NULL)
        rs->t_query = t_query;
    return rs;
}

gb_resampler *gb_resampler_create_filled(double fs, size_t n_in, size_t n_out, double t_first,
                                         double t_last, gb_query_fill fill, void *ctx,
                                         double cutoff_hz)
{
    design d = { 0 };
    if (design_filter(fs, cutoff_hz, &d) != GB_OK)
        return NULL;
    if (n_in < 4 || n_out == 0 || fill == NULL) {
        gb_error_set(GB_EINVAL, "resampler: %zu samples (need 4), %zu queries or no fill", n_in, n_out);
        return NULL;
    }
    double t_end = (double)(n_in - 1) / fs;
    if (!(t_first >= 0.0) || !(t_last >= t_first) || !(t_last <= t_end * (1.0 + 1e-12))) {
        gb_error_set(GB_EINVAL, "resampler: query times %.9g to %.9g s are outside the record "
                     "[0, %.9g] s", t_first, t_last, t_end);
        return NULL;
    }
    gb_resampler *rs = create_core(fs, n_in, n_out, t_first, t_last, &d);
    if (rs == NULL)
        return NULL;
    rs->fill = fill;
    rs->fill_ctx = ctx;
    rs->win = malloc(QCHUNK * sizeof *rs->win);
    rs->win_lo = n_out;   /* nothing filled yet */
    if (rs->win == NULL) {
        gb_resampler_destroy(rs);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    return rs;
}

/* Everything but the query times' source: the filter's spectra, the FFT plans and
 * blocks, the interpolation table, and the 2x-grid origin from the first time. */
static gb_resampler *create_core(double fs, size_t n_in, size_t n_out, double t_first,
                                 double t_last, const design *dp)
{
    const design d = *dp;
    if (n_in > (size_t)INT64_MAX / 4) {
        gb_error_set(GB_ENOMEM, "resampler: %zu samples is too many", n_in);
        return NULL;
    }
    if ((t_last - t_first) * fs > 2.0e9) {
        gb_error_set(GB_EINVAL, "resampler: the query times span more than 2e9 samples");
        return NULL;
    }
    gb_resampler *rs = calloc(1, sizeof *rs);
    if (rs == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    rs->fs = fs;
    rs->n_in = n_in;
    rs->n_out = n_out;
    rs->identity0 = !d.antialias;
    rs->radius = d.radius;
    /* 2048 points at the least: with the single complex inverse below, the cost per
     * output sample is lowest there for the usual radius (81 taps) */
    size_t nfft = next_pow2(8 * d.radius);
    if (nfft < 2048)
        nfft = 2048;
    rs->nfft = nfft;
    rs->hop = nfft - 2 * d.radius;
    size_t nc = nfft / 2 + 1;
    rs->xin = fftwf_malloc(nfft * sizeof(float));
    rs->X = fftwf_malloc(nc * sizeof(fftwf_complex));
    rs->Z = fftwf_malloc(nfft * sizeof(fftwf_complex));
    rs->W = fftwf_malloc(nfft * sizeof(fftwf_complex));
    rs->H0 = fftwf_malloc(nc * sizeof(fftwf_complex));
    rs->H1 = fftwf_malloc(nc * sizeof(fftwf_complex));
    rs->lane1 = calloc(1, sizeof *rs->lane1);
    if (rs->lane1 != NULL)
        rs->lane1_mem = lanes_alloc(rs, rs->lane1, 1);
    rs->table = interp_table();
    rs->bt = malloc(sizeof *rs->bt);
    if (rs->bt == NULL || rs->xin == NULL || rs->Z == NULL || rs->W == NULL ||
        rs->X == NULL || rs->H0 == NULL || rs->H1 == NULL || rs->lane1 == NULL ||
        rs->lane1_mem == NULL || rs->table == NULL) {
        gb_resampler_destroy(rs);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    rs->fwd = gb_fftwf_plan_r2c((int)nfft, rs->xin, rs->X);
    rs->inv = gb_fftwf_plan_c2c_backward((int)nfft, rs->Z, rs->W);
    if (rs->identity0) {
        const size_t half = nfft / 2;
        rs->fwd_half = gb_fftwf_plan_c2c_forward((int)half, (fftwf_complex *)(void *)rs->xin, rs->X);
        rs->inv_half = gb_fftwf_plan_c2c_backward((int)half, rs->Z, rs->W);
        rs->fg = fftwf_malloc(nfft * sizeof *rs->fg);
        if (rs->fg == NULL) {
            gb_resampler_destroy(rs);
            gb_error_set(GB_ENOMEM, "out of memory");
            return NULL;
        }
    }
    if (rs->fwd == NULL || rs->inv == NULL ||
        (rs->identity0 && (rs->fwd_half == NULL || rs->inv_half == NULL))) {
        gb_resampler_destroy(rs);
        gb_error_set(GB_ENOMEM, "resampler: cannot plan an FFT of %zu points", nfft);
        return NULL;
    }
    /* branch 0's kernel is symmetric about 0: its spectrum is real (up to rounding);
     * without anti-aliasing branch 0 is the identity (1/N for the unnormalised inverse) */
    branch_spectrum(&d, 0.0, nfft, rs->xin, rs->H0, rs->fwd);
    for (size_t k = 0; k < nc; k++) {
        rs->H0[k][0] = rs->identity0 ? 1.0f / (float)nfft : rs->H0[k][0];
        rs->H0[k][1] = rs->H0[k][0];   /* twice, for branch_spectra's vectors */
    }
    branch_spectrum(&d, 0.5, nfft, rs->xin, rs->H1, rs->fwd);
    if (rs->identity0)
        make_fg(rs);
    rs->dots_many = dots_many_sse2;
    rs->spectra = branch_spectra_sse2;
    rs->fg_apply = fg_apply_sse2;
#if defined(__x86_64__) && defined(__GNUC__)
    if (__builtin_cpu_supports("avx2")) {
        rs->dots_many = dots_many_avx2;
        rs->spectra = branch_spectra_avx2;
        rs->fg_apply = fg_apply_avx2;
    }
#endif

    /* The queries' kernel positions and phases are planned batch by batch as run
     * reaches them (a stored plan would be 8 bytes per query, and first touching that
     * much fresh memory costs more than planning it again for each call). */
    rs->rate2 = 2.0 * fs;
    rs->base0 = (int64_t)floor(t_first * rs->rate2) - (INTERP_HALF - 1);
    rs->origin = (double)(rs->base0 + (INTERP_HALF - 1));
    /* floor division: the first block's 2x grid starts at or before the first tap */
    int64_t b = rs->base0;
    rs->s_first = b >= 0 ? b / 2 : -((-b + 1) / 2);
    return rs;
}

size_t gb_first_nonfinite(const double *x, size_t n)
{
    /* Adding 2^52 to the exponent field carries into the sign bit exactly when the
     * exponent is all ones (Inf, NaN): an AND, an add and an OR per value, which SSE2
     * vectorises (a compare into a flag does not, nor does an early exit). Then find it. */
    const uint64_t expo = 0x7ff0000000000000ull, one = 1ull << 52, sign = 1ull << 63;
    size_t i = 0;
    while (i < n) {
        size_t end = n - i > 4096 ? i + 4096 : n;
        uint64_t acc = 0;
        for (size_t k = i; k < end; k++) {
            uint64_t u;
            memcpy(&u, x + k, sizeof u);
            acc |= (u & expo) + one;
        }
        if (acc & sign) {
            for (size_t k = i; k < end; k++)
                if (!isfinite(x[k]))
                    return k;
        }
        i = end;
    }
    return n;
}

/* The first non-finite float of v[n] (Inf, NaN: the exponent all ones), or n; the
 * same carry trick as gb_first_nonfinite, on 32 bits. */
static size_t first_nonfinite_float(const float *v, size_t n)
{
    const uint32_t expo = 0x7f800000u, one = 1u << 23, sign = 1u << 31;
    uint32_t acc = 0;
    for (size_t k = 0; k < n; k++) {
        uint32_t u;
        memcpy(&u, v + k, sizeof u);
        acc |= (u & expo) + one;
    }
    if (!(acc & sign))
        return n;
    for (size_t k = 0; k < n; k++)
        if (!isfinite(v[k]))
            return k;
    return n;
}

/* out[i] = (float)(x[i] - offset), i < n; 1 when every out[i] is finite (the carry
 * trick of first_nonfinite_float, in the same pass). The AVX2 clone converts four at
 * a time: the same bits. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static int convert_block(const double *x, size_t n, double offset, float *out)
{
    const uint32_t expo = 0x7f800000u, one = 1u << 23, sign = 1u << 31;
    uint32_t acc = 0;
    for (size_t i = 0; i < n; i++) {
        float f = (float)(x[i] - offset);
        uint32_t u;
        memcpy(&u, &f, sizeof u);
        acc |= (u & expo) + one;
        out[i] = f;
    }
    return !(acc & sign);
}

/* The index into x[n] of extended sample m (even reflection about the end samples). */
static int64_t ext_index(int64_t n, int64_t m)
{
    int64_t period = 2 * (n - 1);
    m %= period;
    if (m < 0)
        m += period;
    return m >= n ? period - m : m;
}

/* GB_EDATA for the non-finite (or, in single precision, out-of-range) input sample k
 * of value v */
static int bad_sample(const gb_resampler *rs, double v, size_t k)
{
    if (!isfinite(v))
        return gb_error_set(GB_EDATA, "signal has %s at sample %zu (t = %.9g s)",
                            isnan(v) ? "NaN" : "Inf", k, (double)k / rs->fs);
    return gb_error_set(GB_EDATA, "signal value %g at sample %zu (t = %.9g s) is beyond the "
                        "resampler's single-precision range (3.4e38)", v, k, (double)k / rs->fs);
}

/* GB_EDATA on the first NaN/Inf in x[a, b) of src, read in windows of at most `span`
 * samples (the samples no block reads are checked this way) */
static int check_range(gb_resampler *rs, const gb_sample_source *src, size_t a, size_t b,
                       size_t span)
{
    while (a < b) {
        size_t e = src->data != NULL || b - a <= span ? b : a + span;
        const double *w = gb_sample_window(src, a, e);
        if (w == NULL) {
            rs->source_failed = 1;
            return gb_error_code();
        }
        size_t bad = gb_first_nonfinite(w, e - a);
        if (bad < e - a)
            return bad_sample(rs, w[bad], a + bad);
        a = e;
    }
    return GB_OK;
}


/* The spectrum Z[N] of y0 + i y1, where y0 and y1 are the real branch outputs with
 * spectra Y0 = X H0 (H0 real) and Y1 = X H1, k <= N/2: Z[k] = Y0[k] + i Y1[k] and, by
 * Hermitian symmetry, Z[N - k] = conj(Y0[k]) + i conj(Y1[k]). One complex inverse
 * transform then gives the 2x grid already interleaved, (y0[j], y1[j]) pairs. */
static void branch_spectra_from(const fftwf_complex *X, const fftwf_complex *H0,
                                const fftwf_complex *H1, fftwf_complex *Z, size_t nfft, size_t k)
{
    const size_t half = nfft / 2;
    const v4f alt = { -1.0f, 1.0f, -1.0f, 1.0f }, conj = { 1.0f, -1.0f, 1.0f, -1.0f };
    /* two bins at a time (same operations as the scalar tail below, so the same bits):
     * H0 holds its real value in both slots */
    for (; k + 2 <= half; k += 2) {
        v4f xv, h0, h1;
        memcpy(&xv, X + k, sizeof xv);
        memcpy(&h0, H0 + k, sizeof h0);
        memcpy(&h1, H1 + k, sizeof h1);
        v4f y0 = xv * h0;
        v4f y1 = xv * __builtin_shufflevector(h1, h1, 0, 0, 2, 2) +
                 __builtin_shufflevector(xv, xv, 1, 0, 3, 2) * __builtin_shufflevector(h1, h1, 1, 1, 3, 3) * alt;
        v4f sy1 = __builtin_shufflevector(y1, y1, 1, 0, 3, 2);  /* (b1, a1) */
        v4f fwd = y0 + sy1 * alt;                                /* (a0 - b1, b0 + a1) */
        v4f bwd = y0 * conj + sy1;                               /* (a0 + b1, a1 - b0) */
        memcpy(Z + k, &fwd, sizeof fwd);
        bwd = __builtin_shufflevector(bwd, bwd, 2, 3, 0, 1);     /* bins N-k-1, N-k */
        memcpy(Z + nfft - k - 1, &bwd, sizeof bwd);
    }
    for (size_t j = 0; j <= half; j++) {
        if (j > 0 && j < k)
            j = k; /* the vector loops did [1, k) */
        if (j > half)
            break;
        float xr = X[j][0], xi = X[j][1], h = H0[j][0];
        float a0 = xr * h, b0 = xi * h;                          /* Y0 */
        float a1 = xr * H1[j][0] + -(xi * H1[j][1]);             /* Y1, as the vector */
        float b1 = xr * H1[j][1] + xi * H1[j][0];
        Z[j][0] = a0 + -b1;
        Z[j][1] = b0 + a1;
        if (j > 0 && j < half) {
            Z[nfft - j][0] = a0 + b1;
            Z[nfft - j][1] = a1 + -b0;
        }
    }
}

static void branch_spectra_sse2(const fftwf_complex *X, const fftwf_complex *H0,
                                const fftwf_complex *H1, fftwf_complex *Z, size_t nfft)
{
    branch_spectra_from(X, H0, H1, Z, nfft, 1);
}

#if defined(__x86_64__) && defined(__GNUC__)
/* Four bins at a time, each lane as the two-bin vectors compute it (the same bits);
 * the rest through branch_spectra_from. */
__attribute__((target("avx2")))
static void branch_spectra_avx2(const fftwf_complex *X, const fftwf_complex *H0,
                                const fftwf_complex *H1, fftwf_complex *Z, size_t nfft)
{
    const size_t half = nfft / 2;
    const v8f alt = { -1.0f, 1.0f, -1.0f, 1.0f, -1.0f, 1.0f, -1.0f, 1.0f };
    const v8f conj = { 1.0f, -1.0f, 1.0f, -1.0f, 1.0f, -1.0f, 1.0f, -1.0f };
    size_t k = 1;
    for (; k + 4 <= half; k += 4) {
        v8f xv, h0, h1;
        memcpy(&xv, X + k, sizeof xv);
        memcpy(&h0, H0 + k, sizeof h0);
        memcpy(&h1, H1 + k, sizeof h1);
        v8f y0 = xv * h0;
        v8f y1 = xv * __builtin_shufflevector(h1, h1, 0, 0, 2, 2, 4, 4, 6, 6) +
                 __builtin_shufflevector(xv, xv, 1, 0, 3, 2, 5, 4, 7, 6) *
                 __builtin_shufflevector(h1, h1, 1, 1, 3, 3, 5, 5, 7, 7) * alt;
        v8f sy1 = __builtin_shufflevector(y1, y1, 1, 0, 3, 2, 5, 4, 7, 6);
        v8f fwd = y0 + sy1 * alt;
        v8f bwd = y0 * conj + sy1;
        memcpy(Z + k, &fwd, sizeof fwd);
        bwd = __builtin_shufflevector(bwd, bwd, 6, 7, 4, 5, 2, 3, 0, 1);   /* bins N-k-3 .. N-k */
        memcpy(Z + nfft - k - 3, &bwd, sizeof bwd);
    }
    branch_spectra_from(X, H0, H1, Z, nfft, k);
}
#endif

/* The block without anti-aliasing: branch 0 is the block's input itself, branch 1
 * y1 = x * h1 the real inverse of Y = X H1. Both real transforms run as complex ones of
 * N/2 points, the textbook way (half the work of the r2c and of the complex inverse of
 * N points that take both branches): the input's pairs (x[2n], x[2n+1]) are one complex
 * signal, whose transform Zc gives X[k] = p_k Zc[k] + q_k conj Zc[N/2 - k] (p, q =
 * (1 -+ i w^k) / 2, w = e^{-2 pi i / N}), and the inverse of a Hermitian Y is that of the
 * N/2 points Z[k] = Y[k] (1 + i w^{-k}) + conj Y[N/2 - k] (1 - i w^{-k}), whose output
 * pairs are (y1[2n], y1[2n+1]). With Y = H1 X both steps are one: Z[k] = F_k Zc[k] +
 * G_k conj Zc[N/2 - k] (indices mod N/2), F and G made once per resampler (make_fg).
 * The valid samples j in [R, N - R) are then interleaved, (x[j], y1[j]), into dst[2M]. */
static void make_fg(gb_resampler *rs)
{
    const size_t nfft = rs->nfft, half = nfft / 2;
    for (size_t k = 0; k < half; k++) {
        const size_t m = half - k;   /* 1 .. half */
        double complex wk = cexp(-2.0 * M_PI * I * (double)k / (double)nfft);
        double complex wm = cexp(-2.0 * M_PI * I * (double)m / (double)nfft);
        double complex hk = (double)rs->H1[k][0] + I * (double)rs->H1[k][1];
        double complex hm = (double)rs->H1[m][0] + I * (double)rs->H1[m][1];
        double complex Pk = hk * (1.0 - I * wk) / 2.0, Qk = hk * (1.0 + I * wk) / 2.0;
        double complex Pm = hm * (1.0 - I * wm) / 2.0, Qm = hm * (1.0 + I * wm) / 2.0;
        double complex winv = conj(wk);
        double complex F = Pk * (1.0 + I * winv) + conj(Qm) * (1.0 - I * winv);
        double complex G = Qk * (1.0 + I * winv) + conj(Pm) * (1.0 - I * winv);
        rs->fg[k][0] = (float)creal(F);
        rs->fg[k][1] = (float)cimag(F);
        rs->fg[half + k][0] = (float)creal(G);
        rs->fg[half + k][1] = (float)cimag(G);
    }
}

/* Z[k] = F_k a + G_k b with a = Zc[k], b = conj Zc[(N/2 - k) mod N/2], for k in [k0, k1):
 * each product as (ar fr - ai fi, ai fr + ar fi), the two added, as the AVX2 twin's
 * addsub lanes compute them (the same bits) */
static void fg_apply_from(const fftwf_complex *Zc, const fftwf_complex *F, const fftwf_complex *G,
                          fftwf_complex *Z, size_t half, size_t k0, size_t k1)
{
    for (size_t k = k0; k < k1; k++) {
        const size_t m = k > 0 ? half - k : 0;
        const float ar = Zc[k][0], ai = Zc[k][1], br = Zc[m][0], bi = -Zc[m][1];
        const float fr = F[k][0], fi = F[k][1], gr = G[k][0], gi = G[k][1];
        Z[k][0] = (ar * fr - ai * fi) + (br * gr - bi * gi);
        Z[k][1] = (ai * fr + ar * fi) + (bi * gr + br * gi);
    }
}

static void fg_apply_sse2(const fftwf_complex *Zc, const fftwf_complex *F, const fftwf_complex *G,
                          fftwf_complex *Z, size_t half)
{
    fg_apply_from(Zc, F, G, Z, half, 0, half);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2")))
static inline __m256 cmul_avx2(__m256 a, __m256 f)
{
    __m256 t1 = _mm256_mul_ps(a, _mm256_moveldup_ps(f));
    __m256 t2 = _mm256_mul_ps(_mm256_permute_ps(a, 0xB1), _mm256_movehdup_ps(f));
    return _mm256_addsub_ps(t1, t2);   /* (ar fr - ai fi, ai fr + ar fi) */
}

__attribute__((target("avx2")))
static void fg_apply_avx2(const fftwf_complex *Zc, const fftwf_complex *F, const fftwf_complex *G,
                          fftwf_complex *Z, size_t half)
{
    const __m256 conj = _mm256_castsi256_ps(_mm256_set_epi32((int)0x80000000, 0, (int)0x80000000, 0,
                                                             (int)0x80000000, 0, (int)0x80000000, 0));
    fg_apply_from(Zc, F, G, Z, half, 0, 1);
    size_t k = 1;
    for (; k + 4 <= half; k += 4) {
        __m256 a = _mm256_loadu_ps(&Zc[k][0]);
        /* Zc[half - k - 3 .. half - k], reversed to half - k .. half - k - 3, conjugated */
        __m256 v = _mm256_loadu_ps(&Zc[half - k - 3][0]);
        __m256 b = _mm256_xor_ps(_mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(v), 0x1B)), conj);
        __m256 z = _mm256_add_ps(cmul_avx2(a, _mm256_loadu_ps(&F[k][0])),
                                 cmul_avx2(b, _mm256_loadu_ps(&G[k][0])));
        _mm256_storeu_ps(&Z[k][0], z);
    }
    fg_apply_from(Zc, F, G, Z, half, k, half);
}
#endif

static void identity_block(gb_resampler *rs, float *dst)
{
    const size_t half = rs->nfft / 2, R = rs->radius, M = rs->hop;
    fftwf_execute(rs->fwd_half);
    rs->fg_apply(rs->X, rs->fg, rs->fg + half, rs->Z, half);
    fftwf_execute(rs->inv_half);
    const float *y0 = rs->xin + R, *y1 = (const float *)(const void *)rs->W + R;
    for (size_t j = 0; j < M; j++) {
        dst[2 * j] = y0[j];
        dst[2 * j + 1] = y1[j];
    }
}

/* One overlap-save block of x (input segment x[m0, m0 + N), extended by reflection at
 * the ends) low-passed onto the channel's 2x grid: the last C samples of the previous
 * block are carried to u[0..C) and moved to this block's offset, the block's 2M
 * samples follow. The block's input is checked for NaN/Inf as it is converted. */
static int filter_block(gb_resampler *rs, const gb_sample_source *src, int64_t m0, lane *ln)
{
    const int64_t n = (int64_t)rs->n_in, R = (int64_t)rs->radius, M = (int64_t)rs->hop;
    const size_t nfft = rs->nfft;
    const int64_t C = 2 * INTERP_TAPS;
    const int inside = m0 >= 0 && m0 + (int64_t)nfft <= n;
    /* the samples the block reads: x[lo, hi] */
    int64_t lo = m0, hi = m0 + (int64_t)nfft - 1;
    if (!inside) {
        lo = n;
        hi = -1;
        for (size_t i = 0; i < nfft; i++) {
            int64_t k = ext_index(n, m0 + (int64_t)i);
            lo = k < lo ? k : lo;
            hi = k > hi ? k : hi;
        }
    }
    const double *xs = gb_sample_window(src, (size_t)lo, (size_t)hi + 1);
    if (xs == NULL) {
        rs->source_failed = 1;
        return gb_error_code();
    }
    const double offset = xs[ext_index(n, m0 + R) - lo];
    size_t bad = nfft;
    if (inside) {
        if (!convert_block(xs, nfft, offset, rs->xin))
            bad = first_nonfinite_float(rs->xin, nfft);
    } else {
        for (size_t i = 0; i < nfft; i++)
            rs->xin[i] = (float)(xs[ext_index(n, m0 + (int64_t)i) - lo] - offset);
        bad = first_nonfinite_float(rs->xin, nfft);
    }
    if (bad < nfft) {
        int64_t k = ext_index(n, m0 + (int64_t)bad);
        return bad_sample(rs, xs[k - lo], (size_t)k);
    }
    float *u = ln->u, carry[2 * INTERP_TAPS];
    memcpy(carry, u + 2 * M, sizeof carry);
    if (rs->identity0) {
        identity_block(rs, u + C);
    } else {
        fftwf_execute_dft_r2c(rs->fwd, rs->xin, rs->X);
        /* both branches through one complex inverse: y0 + i y1 (both real), its pairs
         * (y0, y1) from R on being the block's 2x grid u[C..C + 2M) */
        rs->spectra(rs->X, rs->H0, rs->H1, rs->Z, nfft);
        fftwf_execute_dft(rs->inv, rs->Z, (fftwf_complex *)(void *)ln->out);
    }
    const float shift = (float)(ln->offset - offset);
    for (int64_t j = 0; j < C; j++)
        u[j] = carry[j] + shift;
    ln->offset = offset;
    u += C;
    return GB_OK;
}

/* The filled query times from qi on, at least min(BATCH, n_out - qi) of them (NULL
 * when the fill fails: its error stands) */
static const double *window(gb_resampler *rs, size_t qi)
{
    size_t need = rs->n_out - qi < BATCH ? rs->n_out - qi : BATCH;
    if (qi < rs->win_lo || qi + need > rs->win_lo + rs->win_n) {
        size_t cnt = rs->n_out - qi < QCHUNK ? rs->n_out - qi : QCHUNK;
        if (rs->fill(rs->fill_ctx, qi, cnt, rs->win) != GB_OK)
            return NULL;
        rs->win_lo = qi;
        rs->win_n = cnt;
    }
    return rs->win + (qi - rs->win_lo);
}

/* The channels src[nch] through the resampler, block by block: each channel's block
 * is filtered onto its own 2x grid lanes[c], then every query of the block is
 * interpolated in all channels with one set of weights. y[c] receives y[n_out]
 * (S = 0) or the TSA sum y[S] (S > 0, zeroed by the caller). Every sample is checked
 * for NaN/Inf (the blocks' inputs as they are converted, the samples no block reads
 * separately); on one, *failed (when not NULL) is the channel at fault, and nch when
 * a source failed to read (its message names what failed). Each source is read
 * forward, block after block. */
/* With a sink (S = 0), y[c] holds `cap` outputs: the queries from out_lo on, handed
 * to the sink whenever the next batch would not fit, and at the end. */
typedef struct out_sink {
    gb_resampler_sink fn;
    void *ctx;
    size_t cap, lo;
} out_sink;

static int run(gb_resampler *rs, const gb_sample_source *src, size_t nch, lane *lanes,
               double *const *y, size_t S, size_t *failed, out_sink *sk)
{
    const int64_t n = (int64_t)rs->n_in, R = (int64_t)rs->radius, M = (int64_t)rs->hop;
    const int64_t C = 2 * INTERP_TAPS; /* carried 2x-grid samples */
    const size_t n_out = rs->n_out;
    const double *tq = rs->t_query;
    rs->source_failed = 0;
    for (size_t c = 0; c < nch; c++) {
        if (src[c].length != rs->n_in || (src[c].data == NULL && src[c].window == NULL)) {
            if (failed != NULL)
                *failed = c;
            return gb_error_set(GB_EINVAL, "resampler: a channel of %zu samples for a plan of %zu",
                                src[c].length, rs->n_in);
        }
    }
    /* the samples before the first block */
    int64_t head = rs->s_first - R;
    for (size_t c = 0; c < nch && head > 0; c++) {
        if (check_range(rs, &src[c], 0, (size_t)(head < n ? head : n), rs->nfft) != GB_OK) {
            if (failed != NULL)
                *failed = rs->source_failed ? nch : c;
            return gb_error_code();
        }
    }
    for (size_t c = 0; c < nch; c++)
        lanes[c].offset = 0.0;
    size_t qi = 0;
    int64_t s = rs->s_first;
    for (; qi < n_out; s += M) {
        for (size_t c = 0; c < nch; c++) {
            if (filter_block(rs, &src[c], s - R, &lanes[c]) != GB_OK) {
                if (failed != NULL)
                    *failed = rs->source_failed ? nch : c;
                return gb_error_code();
            }
        }
        /* every query whose kernel ends inside this block (u[0] is grid 2s - C):
         * base + TAPS <= grid_end, i.e. floor(p) <= grid_end + origin - TAPS, i.e.
         * p < lim, with p = t * 2 fs as plan_queries computes it */
        const int64_t grid0 = 2 * s - C - rs->base0, grid_end = 2 * (s + M) - rs->base0;
        const double lim = (double)grid_end + rs->origin - (double)INTERP_TAPS + 1.0;
        while (qi < n_out) {
            const double *tw = tq != NULL ? tq + qi : window(rs, qi);
            if (tw == NULL) {
                if (failed != NULL)
                    *failed = nch;
                return gb_error_code();
            }
            if (!(tw[0] * rs->rate2 < lim))
                break;
            size_t nb = 1;
            while (nb < BATCH && qi + nb < n_out && tw[nb] * rs->rate2 < lim)
                nb++;
            plan_queries(tw, nb, rs->rate2, rs->origin, rs->qb);
            size_t at = qi;
            if (sk != NULL) {
                if (qi - sk->lo + nb > sk->cap) {
                    if (sk->fn(sk->ctx, sk->lo, qi - sk->lo, y) != GB_OK) {
                        if (failed != NULL)
                            *failed = nch;
                        return gb_error_code();
                    }
                    sk->lo = qi;
                }
                at = qi - sk->lo;
            }
            rs->dots_many(rs->qb, nb, grid0, rs->table, rs->bt, lanes, nch, y, at, S);
            qi += nb;
        }
    }
    /* the samples after the last block: its segment ended at s - M - R + N */
    int64_t tail = s - M - R + (int64_t)rs->nfft;
    if (tail < 0)
        tail = 0;
    for (size_t c = 0; c < nch && tail < n; c++) {
        if (check_range(rs, &src[c], (size_t)tail, (size_t)n, rs->nfft) != GB_OK) {
            if (failed != NULL)
                *failed = rs->source_failed ? nch : c;
            return gb_error_code();
        }
    }
    if (sk != NULL && qi > sk->lo) {
        if (sk->fn(sk->ctx, sk->lo, qi - sk->lo, y) != GB_OK) {
            if (failed != NULL)
                *failed = nch;
            return gb_error_code();
        }
        sk->lo = qi;
    }
    return GB_OK;
}

static gb_sample_source memory_source(const gb_resampler *rs, const double *x)
{
    return (gb_sample_source){ .length = rs->n_in, .data = x };
}

int gb_resampler_execute(gb_resampler *rs, const double *x, double *y)
{
    if (rs == NULL || x == NULL || y == NULL)
        return gb_error_set(GB_EINVAL, "resampler: NULL argument");
    const gb_sample_source src = memory_source(rs, x);
    return run(rs, &src, 1, rs->lane1, &y, 0, NULL, NULL);
}

/* the TSA sums' checks and their final scaling, shared by one and many channels */
static int check_revolutions(const gb_resampler *rs, size_t S)
{
    if (S == 0 || rs->n_out % S != 0)
        return gb_error_set(GB_EINVAL, "resampler: %zu query times are not whole revolutions of %zu",
                            rs->n_out, S);
    return GB_OK;
}

static void scale_tsa(const gb_resampler *rs, size_t S, double *tsa)
{
    const double inv = 1.0 / (double)(rs->n_out / S);
    for (size_t j = 0; j < S; j++)
        tsa[j] *= inv;
}

int gb_resampler_execute_tsa(gb_resampler *rs, const double *x, size_t samples_per_rev,
                             double *tsa)
{
    if (rs == NULL || x == NULL || tsa == NULL)
        return gb_error_set(GB_EINVAL, "resampler: NULL argument");
    const size_t S = samples_per_rev;
    if (check_revolutions(rs, S) != GB_OK)
        return gb_error_code();
    memset(tsa, 0, S * sizeof *tsa);
    const gb_sample_source src = memory_source(rs, x);
    int rc = run(rs, &src, 1, rs->lane1, &tsa, S, NULL, NULL);
    if (rc != GB_OK)
        return rc;
    scale_tsa(rs, S, tsa);
    return GB_OK;
}

int gb_resampler_run_sources(gb_resampler *rs, const gb_sample_source *src, size_t n_channels,
                             size_t samples_per_rev, double *const *y, size_t *failed)
{
    if (rs == NULL || src == NULL || y == NULL || n_channels == 0)
        return gb_error_set(GB_EINVAL, "resampler: NULL argument or no channels");
    for (size_t c = 0; c < n_channels; c++)
        if (y[c] == NULL)
            return gb_error_set(GB_EINVAL, "resampler: NULL output for channel %zu", c);
    const size_t S = samples_per_rev;
    if (S > 0 && check_revolutions(rs, S) != GB_OK)
        return gb_error_code();
    lane *lanes = calloc(n_channels, sizeof *lanes);
    float *pool = lanes != NULL ? lanes_alloc(rs, lanes, n_channels) : NULL;
    if (pool == NULL) {
        free(lanes);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t c = 0; c < n_channels && S > 0; c++)
        memset(y[c], 0, S * sizeof *y[c]);
    int rc = run(rs, src, n_channels, lanes, y, S, failed, NULL);
    free(lanes);
    fftwf_free(pool);
    if (rc != GB_OK)
        return rc;
    for (size_t c = 0; c < n_channels && S > 0; c++)
        scale_tsa(rs, S, y[c]);
    return GB_OK;
}

int gb_resampler_execute_tsa_many(gb_resampler *rs, const double *const *x, size_t n_channels,
                                  size_t samples_per_rev, double *const *tsa, size_t *failed)
{
    if (rs == NULL || x == NULL || tsa == NULL || n_channels == 0)
        return gb_error_set(GB_EINVAL, "resampler: NULL argument or no channels");
    for (size_t c = 0; c < n_channels; c++)
        if (x[c] == NULL || tsa[c] == NULL)
            return gb_error_set(GB_EINVAL, "resampler: NULL channel %zu", c);
    if (check_revolutions(rs, samples_per_rev) != GB_OK)
        return gb_error_code();
    gb_sample_source *src = malloc(n_channels * sizeof *src);
    if (src == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t c = 0; c < n_channels; c++)
        src[c] = memory_source(rs, x[c]);
    int rc = gb_resampler_run_sources(rs, src, n_channels, samples_per_rev, tsa, failed);
    free(src);
    return rc;
}

int gb_resampler_run_sink(gb_resampler *rs, const gb_sample_source *src, size_t n_channels,
                          double *const *buf, size_t cap, gb_resampler_sink sink, void *ctx,
                          size_t *failed)
{
    if (rs == NULL || src == NULL || buf == NULL || n_channels == 0 || sink == NULL)
        return gb_error_set(GB_EINVAL, "resampler: NULL argument or no channels");
    if (cap < BATCH)
        return gb_error_set(GB_EINVAL, "resampler: an output buffer of %zu samples (at least %d)",
                            cap, (int)BATCH);
    for (size_t c = 0; c < n_channels; c++)
        if (buf[c] == NULL)
            return gb_error_set(GB_EINVAL, "resampler: NULL output for channel %zu", c);
    lane *lanes = calloc(n_channels, sizeof *lanes);
    float *pool = lanes != NULL ? lanes_alloc(rs, lanes, n_channels) : NULL;
    if (pool == NULL) {
        free(lanes);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    out_sink sk = { sink, ctx, cap, 0 };
    int rc = run(rs, src, n_channels, lanes, buf, 0, failed, &sk);
    free(lanes);
    fftwf_free(pool);
    return rc;
}
