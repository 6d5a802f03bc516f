/* The measurement chain on a recording (docs/tach.md, docs/angle.md, paper Fig. 13): reference (pulses,
 * edge list or angle channel) -> edges -> IAS and theta(t) -> the whole revolutions of the
 * analysed span -> every selected channel read band-limited on a fine angle grid ->
 * orders above S/2 removed over whole revolutions (the anti-alias filter in orders, so
 * any speed law keeps every order below S/2) -> S per revolution -> TSA -> order
 * spectrum -> mesh-order index. The same code runs on bench and model recordings, which
 * is what makes checks 1 and 2 fair. */
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "common/big_alloc.h"
#include "common/threads.h"
#include "common/trace.h"
#include "dsp/dsp_internal.h"
#include "dsp/fftw_plan.h"
#include "dsp/tach_internal.h"
#include "io/recording_stream.h"
#include "chain_internal.h"

#include <math.h>
#include <omp.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void gb_chain_options_init(gb_chain_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    gb_tach_options_init(&opt->tach_opt, 0);
    opt->samples_per_rev = 1024;
    opt->mesh_order = 1;
    opt->to_s = INFINITY;
    opt->max_speed_variation = 0.10;
}

void gb_chain_result_destroy(gb_chain_result *res)
{
    if (res == NULL)
        return;
    gb_tach_destroy(res->tach);
    free(res->t_query);
    if (res->channels != NULL) {
        for (size_t i = 0; i < res->n_channels; i++) {
            free(res->channels[i].name);
            free(res->channels[i].unit);
            free(res->channels[i].tsa);
            free(res->channels[i].orders);
            free(res->channels[i].angle);
        }
    }
    free(res->channels);
    free(res);
}

/* One (rate, length) of the selected channels: channels of one DAQ share it. */
typedef struct rs_slot {
    double fs;
    size_t n;
} rs_slot;

/* A source over a file's channel whose windows are read under the chain's lock, for
 * the formats whose readers hold state shared between channels (a WAV file's frame
 * cache; gb_recording_stream_concurrent): the threads compute in parallel and read one
 * at a time. An HDF5 file's channels are read without it (its driver locks HDF5 itself
 * and inflates outside that lock). Each channel's window is its own and stays valid
 * until the next call on that channel (gb_sample_source), which only its thread makes
 * (docs/angle.md "Both cores"). */
typedef struct locked_source {
    gb_sample_source inner;
    pthread_mutex_t *lock;
} locked_source;

static const double *locked_window(void *ctx, size_t a, size_t b)
{
    locked_source *ls = ctx;
    pthread_mutex_lock(ls->lock);
    const double *p = ls->inner.window(ls->inner.ctx, a, b);
    pthread_mutex_unlock(ls->lock);
    return p;
}

/* The channel indices to process: the requested ones (each must exist, once), or
 * every channel with ppr 0 that is not the tach. */
static int select_channels(const gb_recording_stream *in, const gb_chain_options *opt, int tach_index,
                           size_t **out, size_t *count)
{
    size_t total = gb_recording_stream_count(in);
    size_t cap = opt->channels != NULL ? opt->n_channels : total;
    size_t *idx = malloc((cap > 0 ? cap : 1) * sizeof *idx);
    if (idx == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t k = 0;
    if (opt->channels != NULL) {
        for (size_t i = 0; i < opt->n_channels; i++) {
            gb_channel ch;
            int rc = opt->channels[i] == NULL ? gb_error_set(GB_EINVAL, "chain: NULL channel name")
                                               : gb_recording_stream_get(in, opt->channels[i], &ch);
            if (rc != GB_OK) {
                free(idx);
                return rc;
            }
            int j = gb_recording_stream_find(in, opt->channels[i]);
            for (size_t p = 0; p < k; p++) {
                if (idx[p] == (size_t)j) {
                    free(idx);
                    return gb_error_set(GB_EINVAL, "channel '%s' is listed twice", opt->channels[i]);
                }
            }
            idx[k++] = (size_t)j;
        }
    } else {
        for (size_t i = 0; i < total; i++) {
            gb_channel ch;
            if (gb_recording_stream_channel(in, i, &ch) != GB_OK) {
                free(idx);
                return gb_error_code();
            }
            if ((int)i != tach_index && ch.ppr == 0)
                idx[k++] = i;
        }
    }
    *out = idx;
    *count = k;
    return GB_OK;
}

/* ---- the anti-alias filter in orders --------------------------------------------
 * Every channel is resampled, with no time-domain filter, onto a fine angle grid of M
 * points per revolution, dense enough that nothing its band-limited reconstruction
 * holds folds below S/2 orders at any speed of the analysed revolutions; there the
 * orders above S/2 are removed in the order domain (an ideal low-pass over the whole
 * revolutions, by FFT) and the signal is read at S per revolution. See docs/angle.md. */

#define MAX_FINE_PER_REV ((size_t)1 << 24)

size_t gb_chain_fft_size_at_least(size_t n)
{
    for (size_t m = n + (n & 1);; m += 2) {
        size_t k = m;
        while (k % 2 == 0)
            k /= 2;
        while (k % 3 == 0)
            k /= 3;
        while (k % 5 == 0)
            k /= 5;
        if (k == 1)
            return m;
    }
}

/* Points per revolution of the fine grid for S at the slowest speed min_rev_per_s and
 * the fastest channel rate fs_max (0: no channel): content up to GB_CHAIN_RECON_TOP fs_max at
 * min_rev_per_s is order o_max = GB_CHAIN_RECON_TOP fs_max / min_rev_per_s at most; on M points
 * per revolution it folds to M - o_max or above, which must stay above S/2. */
static int fine_grid_points(size_t S, double fs_max, double min_rev_per_s, const char *tach,
                            size_t *M)
{
    double need = 0.5 * (double)S + 1.0;
    if (fs_max > 0.0)
        need += GB_CHAIN_RECON_TOP * fs_max / (GB_CHAIN_SPEED_SAFETY * min_rev_per_s);
    if (!(need <= (double)MAX_FINE_PER_REV))
        return gb_error_set(GB_EDATA, "tach channel '%s': the shaft turns at %.4g rpm at the slowest, "
                            "too slow to resample a %g Hz channel (%.3g angle points per revolution "
                            "would be needed): analyse a faster part", tach, 60.0 * min_rev_per_s,
                            fs_max, need);
    *M = need <= (double)S ? S : gb_chain_fft_size_at_least((size_t)ceil(need));
    return GB_OK;
}

/* The order-domain low-pass and decimation of R revolutions: n_in = R M points to
 * n_out = R S (both even): bins 0 .. n_out/2 (orders 0 .. S/2) of the r2c spectrum are
 * kept, the rest dropped, and the c2r of n_out points reads the signal at S per
 * revolution (the Nyquist bin, order S/2, by its real part, as sampling it at S per
 * revolution does). Planned once (FFTW_ESTIMATE), executed per channel. */
typedef struct decimator {
    size_t n_in, n_out;
    double *in, *out;
    fftw_complex *spec;
    fftw_plan fwd, inv;
} decimator;

static void decimator_free(decimator *d)
{
    gb_fftw_destroy(d->fwd);
    gb_fftw_destroy(d->inv);
    fftw_free(d->in);
    fftw_free(d->out);
    fftw_free(d->spec);
    memset(d, 0, sizeof *d);
}

static int decimator_init(decimator *d, size_t n_in, size_t n_out)
{
    memset(d, 0, sizeof *d);
    if (n_in > (size_t)INT32_MAX)
        return gb_error_set(GB_ENOMEM, "chain: %zu fine angle points are too many for one FFT", n_in);
    d->n_in = n_in;
    d->n_out = n_out;
    d->in = fftw_malloc(n_in * sizeof *d->in);
    d->out = fftw_malloc(n_out * sizeof *d->out);
    d->spec = fftw_malloc((n_in / 2 + 1) * sizeof *d->spec);
    if (d->in == NULL || d->out == NULL || d->spec == NULL) {
        decimator_free(d);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    d->fwd = gb_fftw_plan_r2c((int)n_in, d->in, d->spec);
    d->inv = gb_fftw_plan_c2r((int)n_out, d->spec, d->out);
    if (d->fwd == NULL || d->inv == NULL) {
        decimator_free(d);
        return gb_error_set(GB_ENOMEM, "chain: cannot plan FFTs of %zu and %zu points", n_in, n_out);
    }
    return GB_OK;
}

static void decimator_run(decimator *d, const double *x, double *y)
{
    memcpy(d->in, x, d->n_in * sizeof *x);
    fftw_execute(d->fwd);
    fftw_execute(d->inv);   /* reads bins 0 .. n_out/2 only */
    const double scale = 1.0 / (double)d->n_in;
    for (size_t j = 0; j < d->n_out; j++)
        y[j] = d->out[j] * scale;
}

/* The fine grid's query times on demand (gb_query_fill): grid points j of
 * theta_start + 2 pi j / M, through the spline's inverse, walking on from the last
 * range. */
typedef struct fine_times {
    const gb_shaft_angle *sa;
    double theta0;
    size_t per_rev, piece;
} fine_times;

static int fill_fine_times(void *ctx, size_t first, size_t count, double *t)
{
    fine_times *ft = ctx;
    return gb_shaft_angle_times_uniform_range(ft->sa, ft->theta0, ft->per_rev, first,
                                              first + count, t, &ft->piece);
}

/* ---- the reference and the analysed revolutions ------------------------------------ */

/* The tach from its channel, of the kind opt->tach_source says: a pulse train (its
 * samples within [from_s, to_s] only, when a span is given), edge times (those within
 * the span), or an angle channel (whole: it is taken as exact, and the span selects
 * the revolutions). */
/* A pulse train that is not in memory: its edges a window at a time (what stays is
 * the edge list, 8 bytes per pulse); NULL with *whole set when the detector needs the
 * channel whole (AC-coupled pulses), NULL after gb_error_set on an error. */
static gb_tach *tach_streamed(gb_recording_stream *in, int tach_index, const gb_channel *tch,
                              const gb_chain_options *opt, const gb_tach_options *topt, int *whole)
{
    *whole = 0;
    gb_sample_source src;
    if (gb_recording_stream_source(in, (size_t)tach_index, &src) != GB_OK)
        return NULL;
    const double fs = tch->sample_rate;
    const size_t n = tch->length;
    size_t i0 = opt->from_s > 0.0 ? (size_t)ceil(opt->from_s * fs) : 0;
    size_t i1 = n > 0 ? n - 1 : 0;
    if (opt->to_s * fs < (double)i1)
        i1 = (size_t)floor(opt->to_s * fs);
    if (n == 0 || i0 > i1) {
        *whole = 1;   /* the whole path gives this case's error */
        return NULL;
    }
    double *times = NULL;
    size_t count = 0;
    if (gb_edges_detect_source(&src, i0, i1 - i0 + 1, fs, &topt->edges, &times, &count, whole) != GB_OK ||
        *whole)
        return NULL;
    gb_tach *tach = NULL;
    if (i0 == 0 && i1 + 1 == n) {
        tach = gb_tach_from_edges(times, count, topt);
    } else {
        const double shift = (double)i0 / fs;
        for (size_t k = 0; k < count; k++)
            times[k] += shift;
        tach = gb_tach_from_edges(times, count, topt);
    }
    free(times);
    return tach;
}

static gb_tach *build_tach(gb_recording_stream *in, int tach_index, const gb_channel *tch,
                           const gb_chain_options *opt, const gb_tach_options *topt)
{
    if (opt->tach_source == GB_TACH_PULSES && tch->data == NULL && tch->length > gb_tach_stream_min()) {
        int whole = 0;
        gb_tach *tach = tach_streamed(in, tach_index, tch, opt, topt, &whole);
        if (tach != NULL || !whole) {
            if (tach == NULL && (opt->from_s > 0.0 || isfinite(opt->to_s)))
                gb_error_prefix("tach channel '%s' from %g to %g s: ", tch->name, opt->from_s, opt->to_s);
            else if (tach == NULL)
                gb_error_prefix("tach channel '%s': ", tch->name);
            return tach;
        }
    }
    const double *x = gb_recording_stream_load(in, (size_t)tach_index);
    if (x == NULL && tch->length > 0)
        return NULL;
    gb_trace_mark("tach read");
    const size_t n = tch->length;
    gb_tach *tach = NULL;
    if (opt->tach_source == GB_TACH_ANGLE) {
        tach = gb_tach_from_angle(x, n, tch->sample_rate, opt->counts_per_rev, topt);
    } else if (opt->tach_source == GB_TACH_EDGES) {
        size_t a = 0, b = n;
        while (a < n && !(x[a] >= opt->from_s))
            a++;
        b = a;
        while (b < n && !(x[b] > opt->to_s))
            b++;
        if (b == a) {
            gb_error_set(GB_EDATA, "no edge time lies within %.6g to %.6g s", opt->from_s, opt->to_s);
            return NULL;
        }
        tach = gb_tach_from_edges(x + a, b - a, topt);
    } else {
        const double fs = tch->sample_rate;
        size_t i0 = opt->from_s > 0.0 ? (size_t)ceil(opt->from_s * fs) : 0;
        size_t i1 = n > 0 ? n - 1 : 0;
        if (opt->to_s * fs < (double)i1)
            i1 = (size_t)floor(opt->to_s * fs);
        if (i0 == 0 && i1 + 1 == n) {
            tach = gb_tach_from_pulses(x, n, fs, topt);
        } else {
            /* the samples of the span alone, as a recording cut to it would give them */
            double *times = NULL;
            size_t count = 0;
            if (gb_edges_detect(x + i0, i1 - i0 + 1, fs, &topt->edges, &times, &count) == GB_OK) {
                const double shift = (double)i0 / fs;
                for (size_t k = 0; k < count; k++)
                    times[k] += shift;
                tach = gb_tach_from_edges(times, count, topt);
            }
            free(times);
        }
    }
    if (tach == NULL && (opt->from_s > 0.0 || isfinite(opt->to_s)))
        gb_error_prefix("tach channel '%s' from %g to %g s: ", tch->name, opt->from_s, opt->to_s);
    else if (tach == NULL)
        gb_error_prefix("tach channel '%s': ", tch->name);
    return tach;
}

static int check_options(const gb_chain_options *opt)
{
    if (opt->tach == NULL || opt->tach[0] == '\0')
        return gb_error_set(GB_EINVAL, "chain: no reference tach channel given");
    if (opt->tach_source != GB_TACH_PULSES && opt->tach_source != GB_TACH_EDGES &&
        opt->tach_source != GB_TACH_ANGLE)
        return gb_error_set(GB_EINVAL, "chain: unknown reference kind %d", (int)opt->tach_source);
    const size_t S = opt->samples_per_rev;
    if (S < 4 || S % 2 != 0 || S > (1u << 24))
        return gb_error_set(GB_EINVAL, "samples per revolution must be even and in [4, 2^24], not %zu", S);
    if (opt->mesh_order < 1 || opt->mesh_order >= S / 2)
        return gb_error_set(GB_EINVAL, "mesh order %zu is not in [1, %zu) for %zu samples per revolution",
                            opt->mesh_order, S / 2, S);
    if (!(opt->from_s >= 0.0) || !isfinite(opt->from_s))
        return gb_error_set(GB_EINVAL, "the analysed span must start at a time >= 0 s, not %g s",
                            opt->from_s);
    if (!(opt->to_s > opt->from_s))
        return gb_error_set(GB_EINVAL, "the analysed span must end after it starts: from %g s to %g s",
                            opt->from_s, opt->to_s);
    if (!(opt->max_speed_variation > 0.0))
        return gb_error_set(GB_EINVAL, "the largest speed variation must be > 0 (a fraction of the "
                            "mean speed; INFINITY: no limit), not %g", opt->max_speed_variation);
    if (opt->jobs < 0)
        return gb_error_set(GB_EINVAL, "chain: jobs must be >= 0 (0: one thread per core), not %d",
                            opt->jobs);
    if (opt->tach_source == GB_TACH_ANGLE &&
        (!(opt->counts_per_rev >= 0.0) || !isfinite(opt->counts_per_rev)))
        return gb_error_set(GB_EINVAL, "counts per revolution must be >= 0 (0: the angle is in rad), "
                            "not %g", opt->counts_per_rev);
    return GB_OK;
}

/* Knots per revolution of an angle reference when neither the options nor the
 * channel give them: a spline knot every 5.625 degrees. */
#define ANGLE_DEFAULT_KNOTS 64

/* What one thread does: some channels of one slot through its own resampler (the
 * channels' TSAs are the same bits in any grouping: gb_resampler_run_sources), then
 * their order-domain filter, TSA and orders. Its error, when it fails, is kept here
 * (the message is the thread's) and set again on the calling thread. */
typedef struct chain_group {
    size_t slot;
    size_t first, count;        /* members[first .. first + count): channel indices */
    gb_resampler *rs;
    fine_times ft;              /* its own walk along the fine grid's times */
    int rc;
    char msg[1024];
} chain_group;

/* One run of the chain: what its sections hand to each other. */
typedef struct chain_run {
    gb_recording_stream *in;
    const gb_chain_options *opt;
    size_t S;
    gb_channel tch;             /* the reference channel */
    int tach_index;
    gb_tach_options topt;
    size_t *sel, nsel;          /* the channels processed */
    gb_chain_result *res;
    rs_slot *slots;
    size_t nslots, *slot_of;
    double **fine, **ybuf;      /* [nsel] the fine-grid signals, what the resampler fills */
    int jobs;                   /* threads */
    chain_group *groups;        /* [ngroups] */
    size_t ngroups, *members;   /* members[nsel]: channel indices, slot by slot */
    gb_sample_source *src;      /* [nsel] each channel's source (locked when windowed) */
    locked_source *lsrc;        /* [nsel] */
    pthread_mutex_t lock;       /* the windowed sources' reads */
    decimator *dec;             /* [jobs] per thread */
    gb_orders **ord;            /* [jobs] per thread */
    double margin, t_end, fs_max;   /* the resampler's margin, the channels' common end */
    size_t k0, k1, P, revs;     /* the analysed revolutions' edges */
    double slowest;             /* rad/s, the slowest spline slope over them */
    size_t M, n_out, n_fine;    /* fine grid points per revolution, the grids' sizes */
    int grid, keep;             /* the time grid kept; the angle signals kept */
    int grid_late;              /* the kept grid's times made with the channels' work */
    fine_times ft;
    double t_first, t_last;
} chain_run;

/* the margin of the resampler's interpolation at each selected rate (no time-domain
 * filter, so it depends on the rate only), the common end, and a span that starts
 * beyond the recording (a wrong option, not bad data) */
static int channels_span(chain_run *c)
{
    c->margin = 0.0;
    c->t_end = INFINITY;
    c->fs_max = 0.0;
    for (size_t i = 0; i < c->nsel; i++) {
        gb_channel ch;
        gb_recording_stream_channel(c->in, c->sel[i], &ch);
        double mg = gb_resampler_margin(ch.sample_rate, 0.0);
        if (isnan(mg))
            return gb_error_prefix("channel '%s': ", ch.name);
        c->margin = fmax(c->margin, mg);
        c->fs_max = fmax(c->fs_max, ch.sample_rate);
        double te = ch.length > 0 ? (double)(ch.length - 1) / ch.sample_rate : 0.0;
        if (te < c->t_end)
            c->t_end = te;
    }
    double rec_end = c->t_end;
    if (c->opt->tach_source != GB_TACH_EDGES && c->tch.length > 0)
        rec_end = fmin(rec_end, (double)(c->tch.length - 1) / c->tch.sample_rate);
    if (isfinite(rec_end) && c->opt->from_s >= rec_end)
        return gb_error_set(GB_EINVAL, "the analysed span starts at %g s, beyond the end of the "
                            "recording (%.6g s)", c->opt->from_s, rec_end);
    return GB_OK;
}

/* the tach and the whole revolutions analysed (gb_chain_choose_revolutions) */
static int analysed_revolutions(chain_run *c)
{
    const gb_chain_options *opt = c->opt;
    gb_chain_result *res = c->res;
    res->tach = build_tach(c->in, c->tach_index, &c->tch, opt, &c->topt);
    if (res->tach == NULL)
        return gb_error_code();
    double lo = fmax(opt->from_s, c->margin), hi = fmin(opt->to_s, c->t_end - c->margin);
    c->P = (size_t)c->topt.ppr;
    c->revs = gb_chain_choose_revolutions(res->tach, lo, hi, &c->k0);
    const double *T = gb_tach_edge_times(res->tach), *A = gb_tach_edge_angles(res->tach);
    if (c->revs == 0) {
        size_t ne = gb_tach_edge_count(res->tach);
        if (isfinite(opt->to_s) || opt->from_s > 0.0)
            return gb_error_set(GB_EDATA, "not one whole revolution of '%s' (%zu pulses per revolution) "
                                "lies within %.6g to %.6g s (edges from %.6g to %.6g s)", c->tch.name,
                                c->P, lo, hi, T[0], T[ne - 1]);
        return gb_error_set(GB_EDATA, "the selected channels are too short for one whole revolution "
                            "of '%s' (edges from %.6g to %.6g s, channels end at %.6g s)", c->tch.name,
                            T[0], T[ne - 1], c->t_end);
    }
    res->revolutions = c->revs;
    c->k1 = c->k0 + c->revs * c->P;
    res->first_edge_s = T[c->k0];
    res->last_edge_s = T[c->k1];
    res->theta_start = A[c->k0];
    res->mean_rpm = 60.0 * (double)c->revs / (T[c->k1] - T[c->k0]);
    return GB_OK;
}

/* The IAS over the analysed revolutions, and the slowest speed the spline has at their
 * edges (what sizes the fine grid). The speed law is judged on whole revolutions (a
 * window of P intervals sliding edge by edge): a tape's or an encoder's uneven stripes
 * make the pulse-to-pulse IAS swing by their own errors (29 % on a real 1000-line
 * encoder turning within 0.8 %), and those do not harm a TSA; a speed that changes over
 * the record does. */
static int speed_law(chain_run *c)
{
    gb_chain_result *res = c->res;
    const double *T = gb_tach_edge_times(res->tach), *A = gb_tach_edge_angles(res->tach);
    const size_t k0 = c->k0, k1 = c->k1, P = c->P;
    size_t n_knots = 0;
    const double *slope = gb_shaft_angle_knot_slopes(gb_tach_shaft_angle(res->tach), &n_knots);
    double rmin = INFINITY, rmax = -INFINITY, slowest = INFINITY;   /* knot k = edge k */
    for (size_t k = k0; k < k1; k++) {
        double r = 60.0 / (2.0 * M_PI) * (A[k + 1] - A[k]) / (T[k + 1] - T[k]);
        rmin = fmin(rmin, r);
        rmax = fmax(rmax, r);
        slowest = fmin(slowest, slope[k]);
    }
    c->slowest = fmin(fmin(slowest, slope[k1]), 2.0 * M_PI * rmin / 60.0);
    if (!(rmin > 0.0) || !(c->slowest > 0.0) || !isfinite(rmax))
        return gb_error_set(GB_EDATA, "tach channel '%s': the shaft does not turn steadily forward "
                            "(min %g rpm)", c->tch.name, rmin);
    double wmin = INFINITY, wmax = -INFINITY;
    for (size_t k = k0; k + P <= k1; k++) {
        double r = 60.0 / (2.0 * M_PI) * (A[k + P] - A[k]) / (T[k + P] - T[k]);
        wmin = fmin(wmin, r);
        wmax = fmax(wmax, r);
    }
    res->min_rpm = wmin;
    res->max_rpm = wmax;
    const double variation = (wmax - wmin) / res->mean_rpm;
    if (variation > c->opt->max_speed_variation)
        return gb_error_set(GB_EDATA, "the speed varies from %.6g to %.6g rpm (%.3g %% of the mean) "
                            "over the analysed revolutions: a TSA needs a steady speed; analyse a "
                            "steady part with --from/--to, or raise --max-speed-variation; over a "
                            "run-up, follow the orders with ordertrack or ordermap; the limit is "
                            "%g %%", wmin, wmax,
                            100.0 * variation, 100.0 * c->opt->max_speed_variation);
    return GB_OK;
}

/* The kept grid's times t[n], in `jobs` ranges at once: each time has the bits of the
 * whole grid's (gb_shaft_angle_times_uniform_range), so the split changes nothing */
static int grid_times(const gb_shaft_angle *sa, double theta0, size_t S, size_t n, double *t, int jobs)
{
    enum { MAX_SPLIT = 64 };
    if (jobs > MAX_SPLIT)
        jobs = MAX_SPLIT;
    if (jobs <= 1 || n < (size_t)jobs * 4096)
        return gb_shaft_angle_times_uniform(sa, theta0, S, n, t);
    int rc[MAX_SPLIT];
    char msg[MAX_SPLIT][256];
#pragma omp parallel for schedule(static, 1) num_threads(jobs)
    for (int q = 0; q < jobs; q++) {
        const size_t j0 = n * (size_t)q / (size_t)jobs, j1 = n * (size_t)(q + 1) / (size_t)jobs;
        size_t piece = 0;
        rc[q] = gb_shaft_angle_times_uniform_range(sa, theta0, S, j0, j1, t + j0, &piece);
        if (rc[q] != GB_OK)
            snprintf(msg[q], sizeof msg[q], "%s", gb_error_message());
    }
    for (int q = 0; q < jobs; q++)
        if (rc[q] != GB_OK)
            return gb_error_set(rc[q], "%s", msg[q]);
    return GB_OK;
}

/* the fine grid's size, and the time grid (kept, or only its ends) */
static int angle_grids(chain_run *c)
{
    gb_chain_result *res = c->res;
    const size_t S = c->S;
    c->M = S;
    if (fine_grid_points(S, c->fs_max, c->slowest / (2.0 * M_PI), c->tch.name, &c->M) != GB_OK)
        return gb_error_code();
    if (c->revs > SIZE_MAX / sizeof(double) / 2 / c->M)
        return gb_error_set(GB_ENOMEM, "angle grid too large (%zu revolutions of %zu points)", c->revs,
                            c->M);
    c->n_out = c->revs * S;
    c->n_fine = c->revs * c->M;
    /* without the grid kept, its times are made as the resampler reaches them, as the
     * fine grid's are (gb_shaft_angle_times_uniform_range: the same bits) */
    c->grid = !(c->opt->drop_time_grid && !c->opt->keep_angle_signals);
    const gb_shaft_angle *sa = gb_tach_shaft_angle(res->tach);
    c->ft = (fine_times){ sa, res->theta_start, c->M, 0 };
    /* with a fine grid the resamplers read its times, not the kept grid's: those are
     * made on the channels' threads, in ranges, as they come free (filter_channels) */
    c->grid_late = c->grid && c->M != S;
    if (c->grid) {
        res->t_query = gb_big_alloc(c->n_out * sizeof *res->t_query);
        if (res->t_query == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
    }
    if (c->grid && !c->grid_late) {
        if (grid_times(sa, res->theta_start, S, c->n_out, res->t_query, c->jobs) != GB_OK)
            return gb_error_code();
        c->t_first = res->t_query[0];
        c->t_last = res->t_query[c->n_out - 1];
    } else {
        fine_times f0 = { sa, res->theta_start, S, 0 };
        if (fill_fine_times(&f0, 0, 1, &c->t_first) != GB_OK ||
            fill_fine_times(&f0, c->n_out - 1, 1, &c->t_last) != GB_OK)
            return gb_error_code();
    }
    /* the fine grid's times are made as the resampler reaches them; its ends here */
    if (c->M != S && fill_fine_times(&c->ft, c->n_fine - 1, 1, &c->t_last) != GB_OK)
        return gb_error_code();
    c->ft.piece = 0;
    return GB_OK;
}

/* The threads: opt->jobs (0: one per core), at most one per channel, one inside
 * another parallel region (a validation's tests run in parallel already). */
static int chain_jobs(const gb_chain_options *opt, size_t nsel)
{
    int jobs = opt->jobs > 0 ? opt->jobs : omp_get_num_procs();
    if (omp_in_parallel())
        jobs = 1;
    if ((size_t)jobs > nsel)
        jobs = (int)nsel;
    return jobs > 0 ? jobs : 1;
}

/* Each slot's channels in at most `jobs` groups of nearly equal size, each with its own
 * resampler (made on the thread that runs the group: group_run). */
static int plan_groups(chain_run *c)
{
    const size_t nsel = c->nsel;
    c->groups = calloc(nsel > 0 ? nsel : 1, sizeof *c->groups);
    c->members = calloc(nsel > 0 ? nsel : 1, sizeof *c->members);
    if (c->groups == NULL || c->members == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t at = 0;
    for (size_t k = 0; k < c->nslots; k++) {
        size_t m = 0;
        for (size_t i = 0; i < nsel; i++)
            m += c->slot_of[i] == k;
        const size_t g = m < (size_t)c->jobs ? m : (size_t)c->jobs;
        /* group q takes the slot's channels q, q + g, q + 2 g, ...: neighbours in a
         * file are often alike (the axes of one sensor) and cost alike to read and
         * inflate, so each thread gets a share of each kind (docs/angle.md "Both
         * cores") */
        for (size_t q = 0; q < g; q++) {
            const size_t first = at;
            for (size_t i = 0, j = 0; i < nsel; i++)
                if (c->slot_of[i] == k && j++ % g == q)
                    c->members[at++] = i;
            c->groups[c->ngroups++] = (chain_group){ .slot = k, .first = first, .count = at - first,
                                                     .ft = c->ft, .rc = GB_OK };
        }
    }
    return GB_OK;
}

/* Room for each thread's order spectrum and decimator (made on it: thread_processors);
 * every channel's source (a file's windows read under the lock) */
static int plan_threads(chain_run *c)
{
    c->dec = calloc((size_t)c->jobs, sizeof *c->dec);
    c->ord = calloc((size_t)c->jobs, sizeof *c->ord);
    c->src = calloc(c->nsel > 0 ? c->nsel : 1, sizeof *c->src);
    c->lsrc = calloc(c->nsel > 0 ? c->nsel : 1, sizeof *c->lsrc);
    if (c->dec == NULL || c->ord == NULL || c->src == NULL || c->lsrc == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < c->nsel; i++) {
        gb_sample_source src;
        if (gb_recording_stream_source(c->in, c->sel[i], &src) != GB_OK)
            return gb_error_prefix("channel '%s': ", c->res->channels[i].name);
        if (src.data == NULL && src.length > 0 && !gb_recording_stream_concurrent(c->in)) {
            c->lsrc[i] = (locked_source){ src, &c->lock };
            src.window = locked_window;
            src.ctx = &c->lsrc[i];
        }
        c->src[i] = src;
    }
    return GB_OK;
}

/* result channel i (the stream's channel c->sel[i], returned in *ch): its name, unit,
 * TSA (zeroed) and orders; GB_ENOMEM */
static int result_channel(chain_run *c, size_t i, gb_channel *ch)
{
    gb_recording_stream_channel(c->in, c->sel[i], ch);
    gb_chain_channel *cc = &c->res->channels[i];
    c->res->n_channels = i + 1;
    cc->name = strdup(ch->name);
    cc->unit = strdup(ch->unit != NULL ? ch->unit : "");
    cc->tsa = calloc(c->S, sizeof *cc->tsa);
    cc->orders = malloc(c->S / 2 * sizeof *cc->orders);
    if (cc->name == NULL || cc->unit == NULL || cc->tsa == NULL || cc->orders == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    return GB_OK;
}

/* every selected channel's result and buffers, their (rate, length) slots, the groups
 * and what each thread needs */
static int plan_channels(chain_run *c)
{
    gb_chain_result *res = c->res;
    const size_t S = c->S, M = c->M, nsel = c->nsel;
    res->channels = calloc(nsel > 0 ? nsel : 1, sizeof *res->channels);
    c->slot_of = calloc(nsel > 0 ? nsel : 1, sizeof *c->slot_of);
    if (res->channels == NULL || c->slot_of == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    c->keep = c->opt->keep_angle_signals;
    const size_t per_channel = c->keep ? c->n_fine : M;   /* what the resampler gives */
    for (size_t i = 0; i < nsel; i++) {
        gb_channel ch;
        if (result_channel(c, i, &ch) != GB_OK)
            return GB_ENOMEM;
        gb_chain_channel *cc = &res->channels[i];
        if (c->keep)
            cc->angle = gb_big_alloc(c->n_out * sizeof *cc->angle);
        if (M != S)
            c->fine[i] = gb_big_alloc(per_channel * sizeof *c->fine[i]);
        if ((c->keep && cc->angle == NULL) || (M != S && c->fine[i] == NULL))
            return gb_error_set(GB_ENOMEM, "out of memory");
        c->ybuf[i] = M != S ? c->fine[i] : c->keep ? cc->angle : cc->tsa;
        size_t k = 0;
        while (k < c->nslots && !(c->slots[k].fs == ch.sample_rate && c->slots[k].n == ch.length))
            k++;
        if (k == c->nslots)
            c->slots[c->nslots++] = (rs_slot){ ch.sample_rate, ch.length };
        c->slot_of[i] = k;
    }
    if (plan_groups(c) != GB_OK || plan_threads(c) != GB_OK)
        return gb_error_code();
    return GB_OK;
}

/* Thread t's order spectrum and, with a fine grid, its order-domain decimator, made on
 * it before its first group (FFTW_ESTIMATE plans on fftw_malloc'd buffers, under the
 * planner's lock: the same plans on any thread) */
static int thread_processors(chain_run *c, int t)
{
    const size_t S = c->S, M = c->M;
    if (c->ord[t] == NULL && (c->ord[t] = gb_orders_create(S)) == NULL)
        return gb_error_code();
    if (M != S && c->dec[t].fwd == NULL &&
        decimator_init(&c->dec[t], c->keep ? c->n_fine : M, c->keep ? c->n_out : S) != GB_OK)
        return gb_error_code();
    return GB_OK;
}

/* One group on thread t: its resampler made, its channels resampled together (sources
 * read forward, block by block), then each low-passed at S/2 orders and decimated to S
 * per revolution, its TSA, orders and index; the resampler destroyed. A NaN/Inf or a
 * read error names its channel. */
static int group_run(chain_run *c, chain_group *g, int t)
{
    gb_chain_result *res = c->res;
    const size_t S = c->S, M = c->M, m = g->count;
    const size_t *mem = c->members + g->first;
    if (thread_processors(c, t) != GB_OK)
        return gb_error_prefix("channel '%s': ", res->channels[mem[0]].name);
    const rs_slot *sl = &c->slots[g->slot];
    g->ft.piece = 0;
    g->rs = c->M == c->S && c->grid
        ? gb_resampler_create(sl->fs, sl->n, res->t_query, c->n_out, 0.0)
        : gb_resampler_create_filled(sl->fs, sl->n, c->n_fine, c->t_first, c->t_last,
                                     fill_fine_times, &g->ft, 0.0);
    if (g->rs == NULL)
        return gb_error_prefix("channel '%s': ", res->channels[mem[0]].name);
    gb_sample_source *src = malloc(m * sizeof *src);
    double **y = malloc(m * sizeof *y);
    int rc = src == NULL || y == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    for (size_t j = 0; j < m && rc == GB_OK; j++) {
        src[j] = c->src[mem[j]];
        y[j] = c->ybuf[mem[j]];
    }
    size_t failed = m;   /* m: no channel at fault (a read error names its own) */
    if (rc == GB_OK)
        rc = gb_resampler_run_sources(g->rs, src, m, c->keep ? 0 : M, y, &failed);
    if (rc != GB_OK && failed < m)
        gb_error_prefix("channel '%s': ", res->channels[mem[failed]].name);
    free(src);
    free(y);
    for (size_t j = 0; j < m && rc == GB_OK; j++) {
        const size_t i = mem[j];
        gb_chain_channel *cc = &res->channels[i];
        if (M != S) {
            decimator_run(&c->dec[t], c->fine[i], c->keep ? cc->angle : cc->tsa);
            free(c->fine[i]);
            c->fine[i] = NULL;
        }
        if (c->keep && gb_tsa_compute(cc->angle, c->revs, S, cc->tsa) != GB_OK)
            rc = gb_error_prefix("channel '%s': ", cc->name);
        else if (gb_orders_execute(c->ord[t], cc->tsa, cc->orders, NULL) != GB_OK)
            rc = gb_error_prefix("channel '%s': ", cc->name);
        else
            cc->index = cc->orders[c->opt->mesh_order];
    }
    gb_resampler_destroy(g->rs);
    g->rs = NULL;
    return rc;
}

/* The kept grid's times in ranges of at least GRID_RANGE, made by the channels' threads
 * after their groups (grid_late): each time has the bits of the whole grid's. */
enum { GRID_RANGE = 1 << 16, GRID_RANGES_MAX = 64 };

typedef struct late_grid {
    size_t n, ranges;
    int rc[GRID_RANGES_MAX];
    char msg[GRID_RANGES_MAX][256];
} late_grid;

static void late_grid_range(chain_run *c, late_grid *lg, size_t q)
{
    const size_t j0 = lg->n * q / lg->ranges, j1 = lg->n * (q + 1) / lg->ranges;
    size_t piece = 0;
    lg->rc[q] = gb_shaft_angle_times_uniform_range(gb_tach_shaft_angle(c->res->tach), c->res->theta_start,
                                                   c->S, j0, j1, c->res->t_query + j0, &piece);
    if (lg->rc[q] != GB_OK)
        snprintf(lg->msg[q], sizeof lg->msg[q], "%s", gb_error_message());
}

/* the groups on c->jobs threads, each thread making its own processors and each group
 * its resampler (thread_processors, group_run), then the late grid's ranges, taken in
 * turn as threads come free; each thread's processors destroyed on it. The first
 * group's error in their order (then the grid's), set again on this thread. */
static int filter_channels(chain_run *c)
{
    late_grid lg = { .n = c->grid_late ? c->n_out : 0 };
    lg.ranges = lg.n / GRID_RANGE + (lg.n > 0);
    if (lg.ranges > GRID_RANGES_MAX)
        lg.ranges = GRID_RANGES_MAX;
    const size_t ng = c->ngroups, ntasks = ng + lg.ranges;
    atomic_size_t next;
    atomic_init(&next, 0);
#pragma omp parallel num_threads(c->jobs)
    {
        const int t = omp_get_thread_num();
        for (;;) {
            const size_t q = atomic_fetch_add_explicit(&next, 1, memory_order_relaxed);
            if (q >= ntasks)
                break;
            if (q >= ng) {
                late_grid_range(c, &lg, q - ng);
                continue;
            }
            chain_group *g = &c->groups[q];
            g->rc = group_run(c, g, t);
            if (g->rc != GB_OK)
                snprintf(g->msg, sizeof g->msg, "%s", gb_error_message());
        }
        decimator_free(&c->dec[t]);
        gb_orders_destroy(c->ord[t]);
        c->ord[t] = NULL;
    }
    for (size_t q = 0; q < c->ngroups; q++)
        if (c->groups[q].rc != GB_OK)
            return gb_error_set(c->groups[q].rc, "%s", c->groups[q].msg);
    for (size_t q = 0; q < lg.ranges; q++)
        if (lg.rc[q] != GB_OK)
            return gb_error_set(lg.rc[q], "%s", lg.msg[q]);
    return GB_OK;
}

/* the reference channel and its ppr (the options', the channel's attribute, or the
 * angle's default knots) */
static int reference(chain_run *c)
{
    if (gb_recording_stream_get(c->in, c->opt->tach, &c->tch) != GB_OK)
        return gb_error_code();
    c->tach_index = gb_recording_stream_find(c->in, c->opt->tach);
    c->topt = c->opt->tach_opt;
    if (c->topt.ppr <= 0)
        c->topt.ppr = c->tch.ppr;
    if (c->topt.ppr <= 0 && c->opt->tach_source == GB_TACH_ANGLE)
        c->topt.ppr = ANGLE_DEFAULT_KNOTS;
    if (c->topt.ppr <= 0)
        return gb_error_set(GB_EINVAL, "tach channel '%s' has no ppr attribute: give the pulses per "
                            "revolution", c->tch.name);
    return GB_OK;
}

static void chain_run_free(chain_run *c)
{
    for (size_t q = 0; q < c->ngroups; q++)
        gb_resampler_destroy(c->groups[q].rs);
    for (size_t i = 0; i < c->nsel && c->fine != NULL; i++)
        free(c->fine[i]);
    free(c->fine);
    free(c->ybuf);
    for (int t = 0; t < c->jobs && c->dec != NULL; t++)
        decimator_free(&c->dec[t]);
    for (int t = 0; t < c->jobs && c->ord != NULL; t++)
        gb_orders_destroy(c->ord[t]);
    free(c->dec);
    free(c->ord);
    free(c->groups);
    free(c->members);
    free(c->src);
    free(c->lsrc);
    free(c->slots);
    free(c->slot_of);
    free(c->sel);
    pthread_mutex_destroy(&c->lock);
}

/* The chain on the channels of `in` (a recording in memory or a file read channel by
 * channel): gb_chain_run and gb_chain_run_file, section by section. */
static int stream_channels(chain_run *c, const gb_chain_stream *st);

static gb_chain_result *run_chain(gb_recording_stream *in, const gb_chain_options *opt,
                                  const gb_chain_stream *st)
{
    if (check_options(opt) != GB_OK)
        return NULL;
    chain_run c = { .in = in, .opt = opt, .S = opt->samples_per_rev, .jobs = 1 };
    /* the tach's read and edges run before the channels are shared out: on the same
     * number of threads (common/threads.h) */
    const int saved_threads = gb_threads_set(opt->jobs);
    if (reference(&c) != GB_OK || select_channels(in, opt, c.tach_index, &c.sel, &c.nsel) != GB_OK) {
        gb_threads_set(saved_threads);
        return NULL;
    }
    pthread_mutex_init(&c.lock, NULL);
    c.jobs = chain_jobs(opt, c.nsel);
    const size_t nsel = c.nsel;
    c.res = calloc(1, sizeof *c.res);
    c.slots = calloc(nsel > 0 ? nsel : 1, sizeof *c.slots);
    c.fine = calloc(nsel > 0 ? nsel : 1, sizeof *c.fine);
    c.ybuf = calloc(nsel > 0 ? nsel : 1, sizeof *c.ybuf);
    int rc = c.res == NULL || c.slots == NULL || c.fine == NULL || c.ybuf == NULL
        ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    if (rc == GB_OK) {
        c.res->samples_per_rev = c.S;
        c.res->mesh_order = opt->mesh_order;
    }
    if (rc == GB_OK)
        gb_trace_mark("select");
    if (rc == GB_OK)
        rc = channels_span(&c);
    if (rc == GB_OK)
        gb_trace_mark("span");
    if (rc == GB_OK)
        rc = analysed_revolutions(&c);
    if (rc == GB_OK)
        gb_trace_mark("revolutions");
    if (rc == GB_OK)
        rc = speed_law(&c);
    if (rc == GB_OK)
        gb_trace_mark("speed law");
    if (rc == GB_OK)
        rc = angle_grids(&c);
    if (rc == GB_OK)
        gb_trace_mark("grids");
    if (rc == GB_OK && st == NULL)
        rc = plan_channels(&c);
    if (rc == GB_OK && st == NULL)
        gb_trace_mark("plans");
    if (rc == GB_OK && st == NULL)
        rc = filter_channels(&c);
    if (rc == GB_OK && st != NULL)
        rc = stream_channels(&c, st);
    gb_trace_mark("channels");
    gb_chain_result *res = c.res;
    chain_run_free(&c);
    gb_threads_set(saved_threads);
    if (rc != GB_OK) {
        gb_chain_result_destroy(res);
        return NULL;
    }
    return res;
}

gb_chain_result *gb_chain_run(const gb_recording *rec, const gb_chain_options *opt)
{
    if (rec == NULL || opt == NULL) {
        gb_error_set(GB_EINVAL, "chain: NULL argument");
        return NULL;
    }
    gb_recording_stream *in = gb_recording_stream_wrap(rec);
    gb_chain_result *res = in != NULL ? run_chain(in, opt, NULL) : NULL;
    gb_recording_stream_close(in);
    gb_trace_mark("close");
    return res;
}

static gb_chain_result *run_file(const char *path, const gb_read_options *ropt,
                                 const gb_chain_options *opt, const gb_chain_stream *st)
{
    if (path == NULL || opt == NULL) {
        gb_error_set(GB_EINVAL, "chain: NULL argument");
        return NULL;
    }
    if (ropt != NULL && ropt->channels != NULL) {
        gb_error_set(GB_EINVAL, "chain: the channels to read follow from the chain's options");
        return NULL;
    }
    gb_read_options ro = { 0 };
    if (ropt != NULL)
        ro = *ropt;
    /* named channels: read the tach and those only (an absent one fails as the read's
     * selection would); else every channel's description, the data as needed */
    const char **load = NULL;
    if (opt->channels != NULL && opt->tach != NULL) {
        load = malloc((opt->n_channels + 1) * sizeof *load);
        if (load == NULL) {
            gb_error_set(GB_ENOMEM, "out of memory");
            return NULL;
        }
        load[ro.n_channels++] = opt->tach;
        for (size_t i = 0; i < opt->n_channels; i++) {
            int dup = opt->channels[i] == NULL;
            for (size_t k = 0; k < ro.n_channels && !dup; k++)
                dup = strcmp(load[k], opt->channels[i]) == 0;
            if (!dup)
                load[ro.n_channels++] = opt->channels[i];
        }
        ro.channels = load;
    }
    gb_recording_stream *in = gb_recording_stream_open(path, &ro);
    free(load);
    gb_trace_mark("open");
    gb_chain_result *res = in != NULL ? run_chain(in, opt, st) : NULL;
    gb_recording_stream_close(in);
    gb_trace_mark("close");
    return res;
}

gb_chain_result *gb_chain_run_file(const char *path, const gb_read_options *ropt,
                                   const gb_chain_options *opt)
{
    return run_file(path, ropt, opt, NULL);
}

/* ---- the streamed angle-domain signals (gb_chain_stream_run, `resample`) ---------------
 * One (rate, length) group of channels at a time, on this thread: the resampler's fine
 * grid handed over 4096 points at a time (gb_resampler_run_sink) into gb_order_filter,
 * whose lead of fine points on each side is the signal's other end (the last `lead`
 * points from a first, short resampler run over them; the first `lead` kept from the
 * main run), and its output to the caller's sink. See docs/angle.md "The streamed
 * filter". */

enum { STREAM_CHUNK = 4096 };

typedef struct stream_group {
    chain_run *c;
    const gb_chain_stream *st;
    const size_t *chan;         /* [k] result channel indices */
    size_t k;
    int first_group;            /* the times go with this group */
    gb_order_filter *f;         /* NULL when M == S: the fine grid is the output */
    double **head;              /* [k][min(lead, n_fine)]: the first fine points */
    size_t lead, nhead;
    size_t j;                   /* outputs handed over */
    double *t;                  /* [STREAM_CHUNK] their times */
    fine_times tt;              /* the S-grid's times, walked forward */
} stream_group;

static int stream_out(void *ctx, const double *const *y, size_t n)
{
    stream_group *g = ctx;
    chain_run *c = g->c;
    const size_t S = c->S;
    for (size_t done = 0; done < n;) {
        size_t m = n - done < STREAM_CHUNK ? n - done : STREAM_CHUNK;
        const double *yy[64];
        const double **yp = g->k <= 64 ? yy : malloc(g->k * sizeof *yp);
        if (yp == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t i = 0; i < g->k; i++) {
            yp[i] = y[i] + done;
            double *tsa = c->res->channels[g->chan[i]].tsa;
            for (size_t q = 0, jj = (g->j + done) % S; q < m; q++) {
                tsa[jj] += yp[i][q];
                if (++jj == S)
                    jj = 0;
            }
        }
        int rc = GB_OK;
        if (g->first_group)
            rc = fill_fine_times(&g->tt, g->j + done, m, g->t);
        if (rc == GB_OK)
            rc = g->st->samples(g->st->ctx, g->chan, g->k, yp, g->first_group ? g->t : NULL, m);
        if (yp != yy)
            free(yp);
        if (rc != GB_OK)
            return gb_error_code() != GB_OK ? gb_error_code() : gb_error_set(rc, "the output failed");
        done += m;
    }
    g->j += n;
    return GB_OK;
}

/* the main resampler run's chunks: the first `lead` kept, all to the filter (or out) */
static int stream_fine(void *ctx, size_t first, size_t count, double *const *buf)
{
    stream_group *g = ctx;
    if (g->f == NULL)
        return stream_out(g, (const double *const *)buf, count);
    for (size_t i = 0; i < g->k && first < g->nhead; i++) {
        size_t m = g->nhead - first < count ? g->nhead - first : count;
        memcpy(g->head[i] + first, buf[i], m * sizeof *buf[i]);
    }
    return gb_order_filter_push(g->f, (const double *const *)buf, count);
}

/* a fine grid's times from an offset (the short run over its last points) */
typedef struct offset_times {
    fine_times ft;
    size_t offset;
} offset_times;

static int fill_offset_times(void *ctx, size_t first, size_t count, double *t)
{
    offset_times *o = ctx;
    return fill_fine_times(&o->ft, o->offset + first, count, t);
}

/* lead points of the periodic extension, x[(from + i) mod n] for i < lead, from
 * buf[k][nbuf] holding x[base .. base + nbuf), pushed in chunks */
static int push_wrapped(stream_group *g, double *const *buf, size_t base, size_t nbuf, size_t n,
                        long long from, double **tmp)
{
    for (size_t done = 0; done < g->lead;) {
        size_t m = g->lead - done < STREAM_CHUNK ? g->lead - done : STREAM_CHUNK;
        for (size_t q = 0; q < m; q++) {
            long long idx = (from + (long long)(done + q)) % (long long)n;
            if (idx < 0)
                idx += (long long)n;
            size_t at = (size_t)idx - base;
            (void)nbuf;
            for (size_t i = 0; i < g->k; i++)
                tmp[i][q] = buf[i][at];
        }
        if (gb_order_filter_push(g->f, (const double *const *)tmp, m) != GB_OK)
            return gb_error_code();
        done += m;
    }
    return GB_OK;
}

static double **alloc_rows(size_t k, size_t n)
{
    double **p = calloc(k, sizeof *p);
    for (size_t i = 0; p != NULL && i < k; i++) {
        p[i] = malloc((n > 0 ? n : 1) * sizeof **p);
        if (p[i] == NULL) {
            for (size_t q = 0; q < i; q++)
                free(p[q]);
            free(p);
            return NULL;
        }
    }
    return p;
}

static void free_rows(double **p, size_t k)
{
    for (size_t i = 0; p != NULL && i < k; i++)
        free(p[i]);
    free(p);
}

static int stream_group_run(chain_run *c, const gb_chain_stream *st, const size_t *chan, size_t k,
                            const gb_sample_source *src, double fs, size_t n_in, int first_group)
{
    gb_chain_result *res = c->res;
    const size_t S = c->S, M = c->M, n_fine = c->n_fine;
    stream_group g = { .c = c, .st = st, .chan = chan, .k = k, .first_group = first_group };
    g.tt = (fine_times){ gb_tach_shaft_angle(res->tach), res->theta_start, S, 0 };
    gb_resampler *rs = NULL, *pre_rs = NULL;
    double **buf = alloc_rows(k, STREAM_CHUNK), **pre = NULL, **tmp = NULL;
    g.t = malloc(STREAM_CHUNK * sizeof *g.t);
    int rc = buf == NULL || g.t == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    size_t failed = k;
    if (rc == GB_OK && M != S) {
        g.f = gb_order_filter_create(M, S, k, c->n_out, stream_out, &g);
        if (g.f == NULL)
            rc = gb_error_code();
        else
            g.lead = gb_order_filter_half_lengths(g.f, NULL, NULL);
        g.nhead = g.lead < n_fine ? g.lead : n_fine;
        if (rc == GB_OK && ((g.head = alloc_rows(k, g.nhead)) == NULL ||
                            (pre = alloc_rows(k, g.nhead)) == NULL ||
                            (tmp = alloc_rows(k, STREAM_CHUNK)) == NULL))
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        /* the last nhead fine points, for the lead before the first */
        offset_times ot = { c->ft, n_fine - g.nhead };
        ot.ft.piece = 0;
        double t0 = 0.0;
        if (rc == GB_OK && fill_offset_times(&ot, 0, 1, &t0) != GB_OK)
            rc = gb_error_code();
        ot.ft.piece = 0;
        if (rc == GB_OK) {
            pre_rs = gb_resampler_create_filled(fs, n_in, g.nhead, t0, c->t_last, fill_offset_times,
                                                &ot, 0.0);
            if (pre_rs == NULL)
                rc = gb_error_code();
        }
        if (rc == GB_OK)
            rc = gb_resampler_run_sources(pre_rs, src, k, 0, pre, &failed);
        if (rc == GB_OK)
            rc = push_wrapped(&g, pre, n_fine - g.nhead, g.nhead, n_fine,
                              (long long)n_fine - (long long)g.lead, tmp);
    }
    fine_times ft = c->ft;
    ft.piece = 0;
    if (rc == GB_OK) {
        rs = gb_resampler_create_filled(fs, n_in, n_fine, c->t_first, c->t_last, fill_fine_times,
                                        &ft, 0.0);
        if (rs == NULL)
            rc = gb_error_code();
    }
    if (rc == GB_OK)
        rc = gb_resampler_run_sink(rs, src, k, buf, STREAM_CHUNK, stream_fine, &g, &failed);
    if (rc == GB_OK && g.f != NULL)
        rc = push_wrapped(&g, g.head, 0, g.nhead, n_fine, 0, tmp);
    if (rc == GB_OK && g.f != NULL)
        rc = gb_order_filter_finish(g.f);
    if (rc == GB_OK && g.j != c->n_out)
        rc = gb_error_set(GB_EINVAL, "chain: %zu angle samples streamed of %zu", g.j, c->n_out);
    if (rc != GB_OK && failed < k)
        gb_error_prefix("channel '%s': ", res->channels[chan[failed]].name);
    gb_resampler_destroy(rs);
    gb_resampler_destroy(pre_rs);
    gb_order_filter_destroy(g.f);
    free_rows(buf, k);
    free_rows(pre, k);
    free_rows(tmp, k);
    free_rows(g.head, k);
    free(g.t);
    return rc;
}

static int stream_channels(chain_run *c, const gb_chain_stream *st)
{
    gb_chain_result *res = c->res;
    const size_t S = c->S, nsel = c->nsel;
    /* a fine grid close to S would need a long interpolator: at least 1.25 S */
    if (c->M != S && 4 * c->M < 5 * S) {
        c->M = gb_chain_fft_size_at_least((5 * S + 3) / 4);
        c->n_fine = c->revs * c->M;
        c->ft.per_rev = c->M;
        c->ft.piece = 0;
        if (fill_fine_times(&c->ft, c->n_fine - 1, 1, &c->t_last) != GB_OK)
            return gb_error_code();
        c->ft.piece = 0;
    }
    res->channels = calloc(nsel > 0 ? nsel : 1, sizeof *res->channels);
    size_t *chan = calloc(nsel > 0 ? nsel : 1, sizeof *chan);
    int *done = calloc(nsel > 0 ? nsel : 1, sizeof *done);
    gb_sample_source *src = calloc(nsel > 0 ? nsel : 1, sizeof *src);
    gb_orders *ord = gb_orders_create(S);
    int rc = res->channels == NULL || chan == NULL || done == NULL || src == NULL
        ? gb_error_set(GB_ENOMEM, "out of memory") : ord == NULL ? gb_error_code() : GB_OK;
    for (size_t i = 0; i < nsel && rc == GB_OK; i++) {
        gb_channel ch;
        if ((rc = result_channel(c, i, &ch)) == GB_OK &&
            gb_recording_stream_source(c->in, c->sel[i], &src[i]) != GB_OK)
            rc = gb_error_prefix("channel '%s': ", res->channels[i].name);
    }
    if (rc == GB_OK && st->begin != NULL && st->begin(st->ctx, res) != GB_OK)
        rc = gb_error_code() != GB_OK ? gb_error_code() : gb_error_set(GB_EIO, "the output failed");
    for (size_t i = 0, first = 1; i < nsel && rc == GB_OK; i++) {
        if (done[i])
            continue;
        gb_channel a;
        gb_recording_stream_channel(c->in, c->sel[i], &a);
        size_t k = 0;
        gb_sample_source *gs = malloc(nsel * sizeof *gs);
        if (gs == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            break;
        }
        for (size_t q = i; q < nsel; q++) {
            gb_channel b;
            gb_recording_stream_channel(c->in, c->sel[q], &b);
            if (!done[q] && b.sample_rate == a.sample_rate && b.length == a.length) {
                done[q] = 1;
                gs[k] = src[q];
                chan[k++] = q;
            }
        }
        rc = stream_group_run(c, st, chan, k, gs, a.sample_rate, a.length, (int)first);
        free(gs);
        first = 0;
    }
    for (size_t i = 0; i < nsel && rc == GB_OK; i++) {
        gb_chain_channel *cc = &res->channels[i];
        const double inv = 1.0 / (double)c->revs;
        for (size_t j = 0; j < S; j++)
            cc->tsa[j] *= inv;
        if (gb_orders_execute(ord, cc->tsa, cc->orders, NULL) != GB_OK)
            rc = gb_error_prefix("channel '%s': ", cc->name);
        else
            cc->index = cc->orders[c->opt->mesh_order];
    }
    gb_orders_destroy(ord);
    free(chan);
    free(done);
    free(src);
    return rc;
}

static gb_chain_options stream_options(const gb_chain_options *opt)
{
    gb_chain_options o = *opt;
    o.keep_angle_signals = 0;
    o.drop_time_grid = 1;
    return o;
}

gb_chain_result *gb_chain_stream_run(const gb_recording *rec, const gb_chain_options *opt,
                                     const gb_chain_stream *st)
{
    if (rec == NULL || opt == NULL || st == NULL || st->samples == NULL) {
        gb_error_set(GB_EINVAL, "chain: NULL argument");
        return NULL;
    }
    const gb_chain_options o = stream_options(opt);
    gb_recording_stream *in = gb_recording_stream_wrap(rec);
    gb_chain_result *res = in != NULL ? run_chain(in, &o, st) : NULL;
    gb_recording_stream_close(in);
    return res;
}

gb_chain_result *gb_chain_stream_file(const char *path, const gb_read_options *ropt,
                                      const gb_chain_options *opt, const gb_chain_stream *st)
{
    if (path == NULL || opt == NULL || st == NULL || st->samples == NULL) {
        gb_error_set(GB_EINVAL, "chain: NULL argument");
        return NULL;
    }
    const gb_chain_options o = stream_options(opt);
    return run_file(path, ropt, &o, st);
}
