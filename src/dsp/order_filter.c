/* The order-domain anti-alias filter that streams (docs/angle.md "The streamed
 * filter"): a signal of M points per revolution low-passed at S/2 orders and read at S
 * per revolution, a block at a time. Two fixed linear-phase kernels, so the output does
 * not depend on how the input is cut into blocks:
 *   1. a Kaiser-windowed sinc FIR at the fine rate, flat to S/2 - 1 orders and 160 dB
 *      down from S/2 orders (transition one order wide: about 10.6 revolutions of
 *      taps), applied by overlap-save with double-precision FFTW r2c/c2r;
 *   2. a Kaiser-windowed sinc interpolator (2 Ki taps, one table row per phase of
 *      j M / S) that reads the filtered signal at the S-per-revolution angles: the
 *      filtered signal fills at most S / (2 M) of the fine rate, its images start at
 *      1 - S / (2 M), and the interpolator is flat over the first and 160 dB down over
 *      the second.
 * Output j lies at input position lead + j M / S, lead = Kf + Ki (the two half-lengths):
 * the caller gives `lead` points before the signal and after it (the chain: the
 * signal's own other end, i.e. the periodic extension over whole revolutions). */
#include "gearbench/dsp.h"
#include "gearbench/error.h"
#include "dsp_internal.h"
#include "fftw_plan.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define OF_ATTEN_DB 160.0
#define OF_MAX_PHASES 16384     /* table rows at most; beyond, weights made per output */
#define OF_OUT_CAP 4096         /* outputs per channel handed to the sink at a time */
#define OF_MAX_HALF ((size_t)1 << 26)

struct gb_order_filter {
    size_t M, S, nch, n_out;
    size_t Kf, Ki, lead;        /* FIR half-length, interpolator half-width, lead */
    size_t nfft, hop;           /* overlap-save block N and its valid outputs N - 2 Kf */
    double beta;
    double fc_fir;              /* FIR cut-off, cycles per fine point */
    fftw_complex *H;            /* [N/2 + 1] the FIR's spectrum, scaled by 1/N */
    double *in;                 /* [nch][N]: each channel's block being filled */
    double *work;               /* [N] */
    fftw_complex *X;            /* [N/2 + 1] */
    fftw_plan fwd, inv;
    size_t fill;                /* samples in the blocks (all channels alike) */
    uint64_t blk0;              /* input position of in[.][0] */
    double *y;                  /* [nch][ycap]: the filtered signal at positions y0 .. */
    size_t ycap, yn;
    uint64_t y0;
    double *table;              /* [P][2 Ki] or NULL (weights per output) */
    size_t P, g;                /* phases: S / g, g = gcd(M, S) */
    double *wrow;               /* [2 Ki] scratch for weights made per output */
    double *out;                /* [nch][OF_OUT_CAP] */
    double **optr;              /* [nch]: its rows */
    size_t on;                  /* outputs in out */
    size_t j;                   /* next output index */
    uint64_t pushed;            /* inputs pushed */
    gb_order_filter_sink sink;
    void *ctx;
};

static size_t of_gcd(size_t a, size_t b)
{
    while (b != 0) {
        size_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* Kaiser's estimate of the half-length for a transition `width` (cycles per sample) */
static size_t half_length(double width)
{
    double taps = (OF_ATTEN_DB - 7.95) / (2.285 * 2.0 * M_PI * width);
    return (size_t)ceil(0.5 * taps) + 1;
}

size_t gb_order_filter_lead(size_t fine_per_rev, size_t samples_per_rev)
{
    const double M = (double)fine_per_rev, S = (double)samples_per_rev;
    if (samples_per_rev < 4 || samples_per_rev % 2 != 0 || fine_per_rev <= samples_per_rev)
        return 0;
    return half_length(1.0 / M) + half_length(1.0 - S / M);
}

/* the interpolator's 2 Ki weights for the phase frac in [0, 1): taps at k - frac,
 * k = -Ki + 1 .. Ki, normalised to a unit sum */
static void interp_weights(const gb_order_filter *f, double frac, double *w)
{
    const long K = (long)f->Ki;
    double sum = 0.0;
    for (long k = -K + 1; k <= K; k++) {
        double tau = (double)k - frac;
        double v = gb_sinc(tau) * gb_kaiser(tau, (double)K, f->beta);
        w[k + K - 1] = v;
        sum += v;
    }
    for (size_t k = 0; k < 2 * f->Ki; k++)
        w[k] /= sum;
}

void gb_order_filter_destroy(gb_order_filter *f)
{
    if (f == NULL)
        return;
    gb_fftw_destroy(f->fwd);
    gb_fftw_destroy(f->inv);
    fftw_free(f->H);
    fftw_free(f->in);
    fftw_free(f->work);
    fftw_free(f->X);
    free(f->y);
    free(f->table);
    free(f->wrow);
    free(f->out);
    free(f->optr);
    free(f);
}

gb_order_filter *gb_order_filter_create(size_t fine_per_rev, size_t samples_per_rev,
                                        size_t n_channels, size_t n_out,
                                        gb_order_filter_sink sink, void *ctx)
{
    const size_t M = fine_per_rev, S = samples_per_rev;
    if (S < 4 || S % 2 != 0 || M <= S || M > ((size_t)1 << 24) || n_channels == 0 ||
        n_channels > 4096 || sink == NULL) {
        gb_error_set(GB_EINVAL, "order filter: %zu fine points per revolution for %zu samples per "
                     "revolution, %zu channels (need S even >= 4, M > S, 1 to 4096 channels and a sink)",
                     M, S, n_channels);
        return NULL;
    }
    gb_order_filter *f = calloc(1, sizeof *f);
    if (f == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    f->M = M;
    f->S = S;
    f->nch = n_channels;
    f->n_out = n_out;
    f->sink = sink;
    f->ctx = ctx;
    f->beta = 0.1102 * (OF_ATTEN_DB - 8.7);
    /* the FIR: pass to S/2 - 1 orders, stop from S/2, cut-off between them */
    f->Kf = half_length(1.0 / (double)M);
    f->fc_fir = ((double)S / 2.0 - 0.5) / (double)M;
    f->Ki = half_length(1.0 - (double)S / (double)M);
    f->lead = f->Kf + f->Ki;
    size_t N = 1024;
    while (N < 4 * (2 * f->Kf + 1))
        N <<= 1;
    f->nfft = N;
    f->hop = N - 2 * f->Kf;
    f->g = of_gcd(M, S);
    f->P = S / f->g;
    f->ycap = f->hop + 2 * f->Ki + 2;
    const size_t nch = n_channels;
    f->H = fftw_malloc((N / 2 + 1) * sizeof *f->H);
    f->X = fftw_malloc((N / 2 + 1) * sizeof *f->X);
    f->in = fftw_malloc(nch * N * sizeof *f->in);
    f->work = fftw_malloc(N * sizeof *f->work);
    f->y = malloc(nch * f->ycap * sizeof *f->y);
    f->out = malloc(nch * OF_OUT_CAP * sizeof *f->out);
    f->wrow = malloc(2 * f->Ki * sizeof *f->wrow);
    f->optr = malloc(nch * sizeof *f->optr);
    if (f->P <= OF_MAX_PHASES)
        f->table = malloc(f->P * 2 * f->Ki * sizeof *f->table);
    if (f->H == NULL || f->X == NULL || f->in == NULL || f->work == NULL || f->y == NULL ||
        f->out == NULL || f->wrow == NULL || f->optr == NULL || (f->P <= OF_MAX_PHASES && f->table == NULL)) {
        gb_order_filter_destroy(f);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    for (size_t c = 0; c < nch; c++)
        f->optr[c] = f->out + c * OF_OUT_CAP;
    f->fwd = gb_fftw_plan_r2c((int)N, f->work, f->X);
    f->inv = gb_fftw_plan_c2r((int)N, f->X, f->work);
    if (f->fwd == NULL || f->inv == NULL) {
        gb_order_filter_destroy(f);
        gb_error_set(GB_ENOMEM, "order filter: cannot plan FFTs of %zu points", N);
        return NULL;
    }
    /* the FIR's taps h[k] = 2 fc sinc(2 fc k) kaiser(k), |k| <= Kf, unit DC gain, at
     * zero phase (k mod N), summed in double */
    memset(f->work, 0, N * sizeof *f->work);
    const long K = (long)f->Kf;
    double sum = 0.0;
    for (long k = -K; k <= K; k++)
        sum += 2.0 * f->fc_fir * gb_sinc(2.0 * f->fc_fir * (double)k) *
               gb_kaiser((double)k, (double)K, f->beta);
    for (long k = -K; k <= K; k++)
        f->work[(size_t)((k + (long)N) % (long)N)] =
            2.0 * f->fc_fir * gb_sinc(2.0 * f->fc_fir * (double)k) *
            gb_kaiser((double)k, (double)K, f->beta) / (sum * (double)N);
    fftw_execute_dft_r2c(f->fwd, f->work, f->H);
    if (f->table != NULL)
        for (size_t p = 0; p < f->P; p++)
            interp_weights(f, (double)(p * f->g) / (double)S, f->table + p * 2 * f->Ki);
    return f;
}

size_t gb_order_filter_half_lengths(const gb_order_filter *f, size_t *fir, size_t *interp)
{
    if (f == NULL)
        return 0;
    if (fir != NULL)
        *fir = f->Kf;
    if (interp != NULL)
        *interp = f->Ki;
    return f->lead;
}

static int flush(gb_order_filter *f)
{
    if (f->on == 0)
        return GB_OK;
    int rc = f->sink(f->ctx, (const double *const *)f->optr, f->on);
    f->on = 0;
    return rc;
}

/* every output whose interpolator support lies in the filtered samples held */
static int emit(gb_order_filter *f)
{
    const size_t twoK = 2 * f->Ki;
    while (f->j < f->n_out) {
        /* position lead + j M / S = lead + base + r / S */
        const uint64_t jm = (uint64_t)f->j * f->M;
        const uint64_t base = f->lead + jm / f->S;
        const size_t r = (size_t)(jm % f->S);
        const uint64_t first = base - f->Ki + 1;   /* first tap's position */
        if (first + twoK > f->y0 + f->yn)
            break;
        const double *w;
        if (f->table != NULL) {
            w = f->table + (r / f->g) * twoK;
        } else {
            interp_weights(f, (double)r / (double)f->S, f->wrow);
            w = f->wrow;
        }
        const size_t at = (size_t)(first - f->y0);
        for (size_t c = 0; c < f->nch; c++) {
            const double *yc = f->y + c * f->ycap + at;
            double s = 0.0;
            for (size_t k = 0; k < twoK; k++)
                s += w[k] * yc[k];
            f->out[c * OF_OUT_CAP + f->on] = s;
        }
        f->j++;
        if (++f->on == OF_OUT_CAP && flush(f) != GB_OK)
            return gb_error_code();
    }
    return GB_OK;
}

/* the full block of every channel through the FIR: positions blk0 + Kf .. + N - Kf
 * appended to y (whose samples no output needs any more dropped first) */
static int run_block(gb_order_filter *f, size_t valid_in)
{
    const size_t N = f->nfft, Kf = f->Kf, hop = f->hop;
    /* keep y from the next output's first tap on */
    uint64_t keep_from = f->y0 + f->yn;
    if (f->j < f->n_out) {
        const uint64_t jm = (uint64_t)f->j * f->M;
        keep_from = f->lead + jm / f->S - f->Ki + 1;
    }
    if (keep_from > f->y0) {
        size_t drop = (size_t)(keep_from - f->y0);
        if (drop > f->yn)
            drop = f->yn;
        for (size_t c = 0; c < f->nch && drop > 0; c++)
            memmove(f->y + c * f->ycap, f->y + c * f->ycap + drop, (f->yn - drop) * sizeof *f->y);
        f->y0 += drop;
        f->yn -= drop;
    }
    if (f->yn + hop > f->ycap)
        return gb_error_set(GB_EINVAL, "order filter: internal buffer overrun (%zu + %zu > %zu)",
                            f->yn, hop, f->ycap);
    if (f->yn == 0)
        f->y0 = f->blk0 + Kf;
    for (size_t c = 0; c < f->nch; c++) {
        double *in = f->in + c * N;
        if (valid_in < N)
            memset(in + valid_in, 0, (N - valid_in) * sizeof *in);
        memcpy(f->work, in, N * sizeof *in);
        fftw_execute_dft_r2c(f->fwd, f->work, f->X);
        for (size_t k = 0; k <= N / 2; k++) {
            const double ar = f->X[k][0], ai = f->X[k][1], hr = f->H[k][0], hi = f->H[k][1];
            f->X[k][0] = ar * hr - ai * hi;
            f->X[k][1] = ar * hi + ai * hr;
        }
        fftw_execute_dft_c2r(f->inv, f->X, f->work);
        memcpy(f->y + c * f->ycap + f->yn, f->work + Kf, hop * sizeof *f->y);
        /* the next block starts hop later: its first 2 Kf inputs are this one's last */
        memmove(in, in + hop, 2 * Kf * sizeof *in);
    }
    f->yn += hop;
    f->blk0 += hop;
    f->fill = 2 * Kf;
    return emit(f);
}

int gb_order_filter_push(gb_order_filter *f, const double *const *x, size_t n)
{
    if (f == NULL || (x == NULL && n > 0))
        return gb_error_set(GB_EINVAL, "order filter: NULL argument");
    const size_t N = f->nfft;
    size_t done = 0;
    while (done < n) {
        size_t take = N - f->fill;
        if (take > n - done)
            take = n - done;
        for (size_t c = 0; c < f->nch; c++) {
            const double *xc = x[c] + done;
            double *in = f->in + c * N + f->fill;
            for (size_t i = 0; i < take; i++) {
                if (!isfinite(xc[i]))
                    return gb_error_set(GB_EDATA, "order filter: channel %zu: sample %llu is %g",
                                        c, (unsigned long long)(f->pushed + done + i), xc[i]);
                in[i] = xc[i];
            }
        }
        f->fill += take;
        done += take;
        if (f->fill == N && run_block(f, N) != GB_OK)
            return gb_error_code();
    }
    f->pushed += n;
    return GB_OK;
}

int gb_order_filter_finish(gb_order_filter *f)
{
    if (f == NULL)
        return gb_error_set(GB_EINVAL, "order filter: NULL argument");
    const uint64_t need = f->n_out > 0
        ? 2 * (uint64_t)f->lead + (uint64_t)(f->n_out - 1) * f->M / f->S + 1 : 0;
    if (f->pushed < need)
        return gb_error_set(GB_EINVAL, "order filter: %llu samples given, %llu needed for %zu outputs",
                            (unsigned long long)f->pushed, (unsigned long long)need, f->n_out);
    /* the partial last blocks, zero-padded: their valid outputs are the ones the
     * inputs given determine */
    while (f->j < f->n_out) {
        size_t before = f->j;
        if (run_block(f, f->fill) != GB_OK)
            return gb_error_code();
        if (f->j == before && f->blk0 > f->pushed)
            return gb_error_set(GB_EINVAL, "order filter: the input ended before output %zu", f->j);
    }
    return flush(f);
}
