/* Order maps over a recording (docs/orders.md): the chain resamples every selected
 * channel at uniform angles of the reference shaft over whatever speed law the record
 * has (the anti-aliasing is in orders, docs/angle.md), and each channel's angle signal
 * becomes an rpm-order map; or each channel's time signal an rpm-frequency map, its
 * frames placed by the shaft speed at their centres. Channels run in parallel, each on
 * its own work buffers, so the bits do not depend on the number of threads. */
#include "gearbench/ordermap_run.h"
#include "gearbench/error.h"
#include "common/big_alloc.h"
#include "common/threads.h"
#include "chain_internal.h"
#include "dsp/dsp_internal.h"
#include "dsp/tach_internal.h"
#include "io/recording_stream.h"

#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void gb_ordermap_run_options_init(gb_ordermap_run_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    gb_chain_options_init(&opt->chain);
    opt->chain.samples_per_rev = 0;
    opt->orders_max = 50.0;
    opt->resolution = 0.25;
    opt->overlap = 0.5;
    opt->rpm_step = 0.0;
    opt->frequency = 0;
    opt->resolution_hz = 0.0;
    opt->max_frequency_hz = 0.0;
    opt->threads = 0;
}

void gb_ordermap_result_destroy(gb_ordermap_result *res)
{
    if (res == NULL)
        return;
    for (size_t i = 0; i < res->n_channels; i++) {
        free(res->channels[i].name);
        free(res->channels[i].unit);
        free(res->channels[i].amplitude);
    }
    free(res->channels);
    free(res->rpm);
    free(res->frames_per_bin);
    free(res->axis);
    free(res->frame_rpm);
    free(res->frame_time_s);
    gb_tach_destroy(res->tach);
    free(res);
}

static int check_options(const gb_ordermap_run_options *opt, size_t *W)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "order map: NULL options");
    if (!(opt->orders_max > 0.0) || !(opt->orders_max < (double)(1u << 22)))
        return gb_error_set(GB_EINVAL, "order map: highest order %g is not in (0, 2^22)", opt->orders_max);
    if (!opt->frequency) {
        double w = 1.0 / opt->resolution;
        if (!(opt->resolution > 0.0 && opt->resolution <= 1.0) || fabs(w - floor(w + 0.5)) > 1e-9 * w)
            return gb_error_set(GB_EINVAL, "order map: resolution %g orders is not 1/W for a whole number "
                                           "W of revolutions (1, 0.5, 0.25, 0.2, 0.1, ...)", opt->resolution);
        *W = (size_t)floor(w + 0.5);
        size_t S = opt->chain.samples_per_rev;
        if (S != 0 && !(opt->orders_max < (double)S / 2.0))
            return gb_error_set(GB_EINVAL, "order map: highest order %g is not below S/2 = %zu",
                                opt->orders_max, S / 2);
    } else if (!(opt->resolution_hz >= 0.0) || !isfinite(opt->resolution_hz)) {
        return gb_error_set(GB_EINVAL, "frequency map: resolution %g Hz is not a finite number >= 0",
                            opt->resolution_hz);
    }
    if (!(opt->overlap >= 0.0 && opt->overlap <= 0.95))
        return gb_error_set(GB_EINVAL, "order map: overlap %g is not in [0, 0.95]", opt->overlap);
    if (opt->threads < 0)
        return gb_error_set(GB_EINVAL, "order map: %d threads", opt->threads);
    return GB_OK;
}

static gb_ordermap_result *result_new(size_t n_channels)
{
    gb_ordermap_result *r = calloc(1, sizeof *r);
    if (r != NULL && n_channels > 0)
        r->channels = calloc(n_channels, sizeof *r->channels);
    if (r == NULL || (n_channels > 0 && r->channels == NULL)) {
        free(r);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    r->n_channels = n_channels;
    return r;
}

/* copy the map's axes and bins into the result */
static int take_axes(gb_ordermap_result *r, const gb_ordermap *m)
{
    const double *axis, *rpm, *frpm;
    const size_t *frames;
    gb_ordermap_axis(m, &r->n_axis, &axis);
    gb_ordermap_bins(m, &r->n_rpm, &rpm, &frames, &r->rpm_step);
    gb_ordermap_frames(m, &r->n_frames, &frpm, &r->frame_len, &r->hop);
    r->axis = malloc(r->n_axis * sizeof *r->axis);
    r->rpm = malloc(r->n_rpm * sizeof *r->rpm);
    r->frames_per_bin = malloc(r->n_rpm * sizeof *r->frames_per_bin);
    r->frame_rpm = malloc(r->n_frames * sizeof *r->frame_rpm);
    r->frame_time_s = malloc(r->n_frames * sizeof *r->frame_time_s);
    if (r->axis == NULL || r->rpm == NULL || r->frames_per_bin == NULL || r->frame_rpm == NULL ||
        r->frame_time_s == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    memcpy(r->axis, axis, r->n_axis * sizeof *axis);
    memcpy(r->rpm, rpm, r->n_rpm * sizeof *rpm);
    memcpy(r->frames_per_bin, frames, r->n_rpm * sizeof *frames);
    memcpy(r->frame_rpm, frpm, r->n_frames * sizeof *frpm);
    return GB_OK;
}

static char *dup_or_empty(const char *s)
{
    const char *v = s != NULL ? s : "";
    char *d = malloc(strlen(v) + 1);
    if (d != NULL)
        strcpy(d, v);
    return d;
}

/* the map of signals y[c] for every channel, channels in parallel: each its own work
 * object, so that each channel's bits are those of one thread */
static int map_channels(gb_ordermap_result *r, const gb_ordermap *m, const double *const *y, int threads)
{
    const size_t nc = r->n_channels, cells = r->n_rpm * r->n_axis;
    for (size_t c = 0; c < nc; c++) {
        r->channels[c].amplitude = malloc((cells > 0 ? cells : 1) * sizeof(double));
        if (r->channels[c].amplitude == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
    }
    int nt = threads > 0 ? threads : omp_get_max_threads();
    if ((size_t)nt > nc)
        nt = nc > 0 ? (int)nc : 1;
    gb_ordermap_work **work = calloc((size_t)nt, sizeof *work);
    if (work == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = GB_OK;
    for (int t = 0; t < nt && rc == GB_OK; t++)
        if ((work[t] = gb_ordermap_work_create(m)) == NULL)
            rc = gb_error_code();
    /* the first failing channel (lowest index) reports, whatever the threads' order */
    size_t failed = nc;
    int failed_rc = GB_OK;
    char msg[1024] = "";
    if (rc == GB_OK) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
        for (size_t c = 0; c < nc; c++) {
            int e = gb_ordermap_execute(m, work[omp_get_thread_num()], y[c], r->channels[c].amplitude);
            if (e != GB_OK) {
#pragma omp critical(gb_ordermap_failure)
                if (c < failed) {
                    failed = c;
                    failed_rc = e;
                    strncpy(msg, gb_error_message(), sizeof msg - 1);
                }
            }
        }
        if (failed < nc)
            rc = gb_error_set(failed_rc, "channel '%s': %s", r->channels[failed].name, msg);
    }
    for (int t = 0; t < nt; t++)
        gb_ordermap_work_destroy(work[t]);
    free(work);
    return rc;
}

/* Where the channels come from: a recording in memory, or a file read a channel at a
 * time into each thread's own buffer (one handle, read under a lock: one thread at a
 * time per handle, unless the reader serialises itself: an HDF5 file's driver locks
 * HDF5 and inflates each channel's chunks outside that lock, so that the threads
 * inflate in parallel; gb_recording_stream_concurrent), so that six channels of a
 * minute need two buffers, not six. */
typedef struct map_input {
    const gb_recording *rec;           /* or */
    gb_recording_file *file;
    const char *path;                  /* the file's, for the chain */
    const gb_read_options *ropt;
    int concurrent;                    /* file: its channels may be read from several threads */
} map_input;

static size_t input_count(const map_input *in)
{
    return in->rec != NULL ? gb_recording_count(in->rec) : gb_recording_file_count(in->file);
}

static int input_channel(const map_input *in, size_t i, gb_channel *c)
{
    return in->rec != NULL ? gb_recording_channel(in->rec, i, c) : gb_recording_file_channel(in->file, i, c);
}

static int input_find(const map_input *in, const char *name)
{
    if (in->rec != NULL)
        return gb_recording_find(in->rec, name);
    for (size_t i = 0; i < gb_recording_file_count(in->file); i++) {
        gb_channel c;
        if (gb_recording_file_channel(in->file, i, &c) == GB_OK && strcmp(c.name, name) == 0)
            return (int)i;
    }
    return -1;
}

/* channel i's samples: the recording's own, or read into buf[len] */
static int input_samples(const map_input *in, size_t i, double *buf, size_t len, const double **x)
{
    if (in->rec != NULL) {
        gb_channel c;
        int rc = gb_recording_channel(in->rec, i, &c);
        *x = c.data;
        return rc;
    }
    int rc;
    if (in->concurrent) {
        rc = gb_recording_file_read(in->file, i, 0, buf, len);
    } else {
#pragma omp critical(gb_ordermap_read)
        rc = gb_recording_file_read(in->file, i, 0, buf, len);
    }
    *x = buf;
    return rc;
}

/* The order map's fine angle grid (docs/orders.md "How the angle signals are made"):
 * M points per revolution with M > 0.55 fs / (0.95 f_min) + orders_max + 1, 5-smooth,
 * even: the sampled signal holds nothing above 0.55 fs (what the band-limited
 * interpolation keeps), i.e. no order above 0.55 fs / f at speed f, and on M points per
 * revolution such an order folds to M - 0.55 fs / f_min or above, beyond the map's
 * highest order, at every speed of the analysed revolutions (docs/angle.md's rule with
 * orders_max for S/2). The frames are cut from this grid directly: their spectra hold
 * the orders up to orders_max exactly, so no decimation to a coarser grid is needed. */
/* the slowest speed (rev/s) over the analysed revolutions: the pulse intervals' mean
 * speeds and the spline's slopes at the edges, as the chain sizes its own grid */
static double slowest_rev_per_s(const gb_tach *tach, double first_s, double last_s)
{
    const double *T = gb_tach_edge_times(tach), *A = gb_tach_edge_angles(tach);
    size_t n = gb_tach_edge_count(tach), nk = 0;
    const double *slope = gb_shaft_angle_knot_slopes(gb_tach_shaft_angle(tach), &nk);
    double w = INFINITY;
    for (size_t k = 0; k + 1 < n; k++) {
        if (T[k] < first_s - 1e-12 || T[k + 1] > last_s + 1e-12)
            continue;
        w = fmin(w, (A[k + 1] - A[k]) / (T[k + 1] - T[k]));
        if (k < nk)
            w = fmin(w, slope[k]);
        if (k + 1 < nk)
            w = fmin(w, slope[k + 1]);
    }
    return w / (2.0 * M_PI);
}

/* The grid follows the speed (docs/orders.md "How the angle signals are made"): the
 * frames are taken SEG_FRAMES at a time, and each such segment is read on the coarsest
 * grid M_s = M / d that its own slowest speed allows (d dividing M and the hop, so that
 * every frame starts and ends on a grid point at the same angles for every d). A
 * run-up's fast end needs a third of the points of its slow end. */
#define SEG_FRAMES 32

typedef struct segment {
    size_t fa, fb;        /* its frames */
    size_t d;             /* M / M_s */
    size_t map;           /* the map (FFT size) of that d */
    size_t n;             /* grid points: from frame fa's first to frame fb - 1's last */
    double *t;            /* [n] their times (in order_job.times), s from sample i0 */
    size_t i0, n_in;      /* the samples the segment reads: its span and the interpolation's
                             margin (each segment's resampler checks and filters only those) */
} segment;

/* what the order map's threads share */
typedef struct order_job {
    const map_input *in;
    const int *idx;
    gb_ordermap_result *r;
    const gb_ordermap *global;   /* bins */
    gb_ordermap **maps;
    size_t n_maps;
    const segment *seg;
    double *times;               /* every segment's times, one block (owned) */
    size_t n_seg, max_n, nf, L;
    double fs;
    size_t len;
} order_job;

/* channels c = t, t + nt, ... on one thread: its own resamplers (one per segment),
 * buffers and map work, so that every channel's bits are those of one thread */
static int order_thread(const order_job *j, int t, int nt, size_t *failed)
{
    gb_resampler **rs = calloc(j->n_seg, sizeof *rs);
    gb_ordermap_work **w = calloc(j->n_maps, sizeof *w);
    double *y = gb_big_alloc((j->max_n > 0 ? j->max_n : 1) * sizeof *y);
    double *xbuf = j->in->rec == NULL ? gb_big_alloc(j->len * sizeof *xbuf) : NULL;
    double *power = malloc((j->nf * j->L > 0 ? j->nf * j->L : 1) * sizeof *power);
    double *acc = malloc((j->r->n_rpm * j->L > 0 ? j->r->n_rpm * j->L : 1) * sizeof *acc);
    int rc = rs == NULL || w == NULL || y == NULL || (j->in->rec == NULL && xbuf == NULL) || power == NULL ||
             acc == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    for (size_t s = 0; rc == GB_OK && s < j->n_seg; s++)
        if ((rs[s] = gb_resampler_create(j->fs, j->seg[s].n_in, j->seg[s].t, j->seg[s].n, 0.0)) == NULL)
            rc = gb_error_code();
    for (size_t k = 0; rc == GB_OK && k < j->n_maps; k++)
        if ((w[k] = gb_ordermap_work_create(j->maps[k])) == NULL)
            rc = gb_error_code();
    const size_t *bin = gb_ordermap_frame_bins(j->global);
    const size_t L = j->L;
    for (size_t c = (size_t)t; rc == GB_OK && c < j->r->n_channels; c += (size_t)nt) {
        const double *x = NULL;
        rc = input_samples(j->in, (size_t)j->idx[c], xbuf, j->len, &x);
        for (size_t s = 0; rc == GB_OK && s < j->n_seg; s++) {
            const segment *g = &j->seg[s];
            rc = gb_resampler_execute(rs[s], x + g->i0, y);
            if (rc == GB_OK)
                rc = gb_ordermap_execute_frames(j->maps[g->map], w[g->map], y, g->fa, g->fb - g->fa,
                                                power + g->fa * L);
        }
        if (rc != GB_OK) {
            *failed = c;
            break;
        }
        /* the frames of each bin power averaged, in frame order */
        memset(acc, 0, j->r->n_rpm * L * sizeof *acc);
        for (size_t f = 0; f < j->nf; f++)
            for (size_t i = 0; i < L; i++)
                acc[bin[f] * L + i] += power[f * L + i];
        double *amp = j->r->channels[c].amplitude;
        for (size_t b = 0; b < j->r->n_rpm; b++) {
            const double inv = 1.0 / (double)j->r->frames_per_bin[b];
            for (size_t i = 0; i < L; i++)
                amp[b * L + i] = sqrt(acc[b * L + i] * inv);
        }
    }
    for (size_t s = 0; rs != NULL && s < j->n_seg; s++)
        gb_resampler_destroy(rs[s]);
    for (size_t k = 0; w != NULL && k < j->n_maps; k++)
        gb_ordermap_work_destroy(w[k]);
    free(rs);
    free(w);
    free(y);
    free(xbuf);
    free(power);
    free(acc);
    return rc;
}

static int order_channels(const order_job *j, int threads)
{
    const size_t nc = j->r->n_channels, cells = j->r->n_rpm * j->r->n_axis;
    for (size_t c = 0; c < nc; c++) {
        j->r->channels[c].amplitude = malloc((cells > 0 ? cells : 1) * sizeof(double));
        if (j->r->channels[c].amplitude == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
    }
    int nt = threads > 0 ? threads : omp_get_max_threads();
    if ((size_t)nt > nc)
        nt = nc > 0 ? (int)nc : 1;
    /* the first failing channel (lowest index) reports, whatever the threads' order */
    size_t failed = nc;
    int failed_rc = GB_OK;
    char msg[1024] = "";
#pragma omp parallel num_threads(nt)
    {
        size_t mine = nc;
        int rc = order_thread(j, omp_get_thread_num(), omp_get_num_threads(), &mine);
        if (rc != GB_OK) {
#pragma omp critical(gb_ordermap_failure)
            if (mine < failed || failed == nc) {
                failed = mine;
                failed_rc = rc;
                strncpy(msg, gb_error_message(), sizeof msg - 1);
            }
        }
    }
    if (failed_rc != GB_OK)
        return failed < nc ? gb_error_set(failed_rc, "channel '%s': %s", j->r->channels[failed].name, msg)
                           : gb_error_set(failed_rc, "%s", msg);
    return GB_OK;
}

/* the slowest speed (rev/s) of each analysed revolution r < R: its pulse intervals' mean
 * speeds and the spline's slopes at its edges */
static int revolution_speeds(const gb_tach *tach, double first_s, size_t R, double *out)
{
    const double *T = gb_tach_edge_times(tach), *A = gb_tach_edge_angles(tach);
    size_t n = gb_tach_edge_count(tach), nk = 0, k0 = 0, P = (size_t)gb_tach_ppr(tach);
    const double *slope = gb_shaft_angle_knot_slopes(gb_tach_shaft_angle(tach), &nk);
    while (k0 < n && T[k0] < first_s)
        k0++;
    if (P == 0 || k0 + R * P >= n || nk < n)
        return gb_error_set(GB_EDATA, "order map: the tach's edges do not cover the analysed revolutions");
    for (size_t r = 0; r < R; r++) {
        double w = INFINITY;
        for (size_t k = k0 + r * P; k < k0 + (r + 1) * P; k++)
            w = fmin(w, fmin((A[k + 1] - A[k]) / (T[k + 1] - T[k]), fmin(slope[k], slope[k + 1])));
        out[r] = w / (2.0 * M_PI);
    }
    return GB_OK;
}

/* segment g's grid times (its t[] already placed) from the theta(t) inverse, made
 * relative to its first sample i0, and the samples it reads */
static int segment_times(const order_job *j, const gb_shaft_angle *sa, double theta0, size_t M, size_t hop,
                         segment *g)
{
    const size_t a = g->fa * hop;
    size_t piece = 0;
    int rc = gb_shaft_angle_times_uniform_range(sa, theta0, M / g->d, a / g->d, a / g->d + g->n, g->t, &piece);
    if (rc != GB_OK)
        return rc;
    /* the span's samples and a margin of twice the interpolation's support */
    const double pad = 2.0 * gb_resampler_margin(j->fs, 0.0) * j->fs + 64.0;
    double lo = floor(g->t[0] * j->fs - pad), hi = ceil(g->t[g->n - 1] * j->fs + pad);
    g->i0 = lo > 0.0 ? (size_t)lo : 0;
    size_t i1 = hi < (double)(j->len - 1) ? (size_t)hi : j->len - 1;
    g->n_in = i1 - g->i0 + 1;
    const double t0 = (double)g->i0 / j->fs;
    for (size_t i = 0; i < g->n; i++)
        g->t[i] = fmin(fmax(g->t[i] - t0, 0.0), (double)(g->n_in - 1) / j->fs);
    return GB_OK;
}

typedef struct seg_job {
    const order_job *j;
    const gb_shaft_angle *sa;
    double theta0;
    size_t M, hop;
    segment *seg;
    int *rc;
} seg_job;

static void seg_one(void *ctx, size_t s, int t)
{
    (void)t;
    const seg_job *q = ctx;
    q->rc[s] = segment_times(q->j, q->sa, q->theta0, q->M, q->hop, &q->seg[s]);
}

/* the segments, their grids' divisors and times, and one map per divisor */
static int plan_segments(order_job *j, const gb_tach *tach, double first_s, double theta0, size_t R,
                         size_t M, size_t W, size_t hop, const gb_ordermap_options *mo, const double *frpm,
                         gb_ordermap *global, double need_floor, double orders_max, segment **seg_out)
{
    const size_t N = W * M, nf = j->nf, nseg = (nf + SEG_FRAMES - 1) / SEG_FRAMES;
    double *rev = malloc(R * sizeof *rev);
    segment *seg = calloc(nseg > 0 ? nseg : 1, sizeof *seg);
    j->maps = calloc(nseg + 1, sizeof *j->maps);
    size_t *map_d = calloc(nseg + 1, sizeof *map_d);
    *seg_out = seg;
    int rc = rev == NULL || seg == NULL || j->maps == NULL || map_d == NULL
        ? gb_error_set(GB_ENOMEM, "out of memory") : revolution_speeds(tach, first_s, R, rev);
    j->maps[0] = global;
    map_d[0] = 1;
    j->n_maps = 1;
    const gb_shaft_angle *sa = gb_tach_shaft_angle(tach);
    j->max_n = 0;
    for (size_t s = 0; rc == GB_OK && s < nseg; s++) {
        segment *g = &seg[s];
        g->fa = s * SEG_FRAMES;
        g->fb = g->fa + SEG_FRAMES < nf ? g->fa + SEG_FRAMES : nf;
        const size_t a = g->fa * hop, b = (g->fb - 1) * hop + N;   /* samples of the M grid */
        double slow = INFINITY;
        for (size_t r = a / M; r < R && r * M < b; r++)
            slow = fmin(slow, rev[r]);
        const double need = fmax(need_floor, GB_CHAIN_RECON_TOP * j->fs / (GB_CHAIN_SPEED_SAFETY * slow) + orders_max + 1.0);
        g->d = 1;
        for (size_t d = M / 4; d > 1; d--) {
            if (M % d == 0 && hop % d == 0 && (M / d) % 2 == 0 && (N / d) % 2 == 0 && (double)(M / d) >= need) {
                g->d = d;
                break;
            }
        }
        size_t k = 0;
        while (k < j->n_maps && map_d[k] != g->d)
            k++;
        if (k == j->n_maps) {
            gb_ordermap_options o = *mo;
            o.samples_per_rev = M / g->d;
            size_t h = 0;
            gb_ordermap *mk = gb_ordermap_frame_count(&o, R, &h) == nf && h * g->d == hop
                ? gb_ordermap_create(&o, R, frpm, nf) : NULL;
            if (mk == NULL) {
                g->d = 1;   /* this divisor does not give the same frames: the full grid */
                k = 0;
            } else {
                j->maps[k] = mk;
                map_d[k] = g->d;
                j->n_maps++;
            }
        }
        g->map = k;
        g->n = (b - a) / g->d;
        j->max_n = g->n > j->max_n ? g->n : j->max_n;
    }
    /* every segment's times in one block (2 MiB pages: first touching 4 KiB ones costs
     * more than computing the times, common/big_alloc.c) */
    size_t total = 0;
    for (size_t s = 0; rc == GB_OK && s < nseg; s++)
        total += seg[s].n;
    if (rc == GB_OK && (j->times = gb_big_alloc((total > 0 ? total : 1) * sizeof *j->times)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t s = 0, at = 0; rc == GB_OK && s < nseg; s++) {
        seg[s].t = j->times + at;
        at += seg[s].n;
    }
    /* each segment's times on its own walk from the first piece: the same bits on any
     * number of threads; the lowest failing segment, timed again here, reports */
    int *seg_rc = rc == GB_OK ? calloc(nseg > 0 ? nseg : 1, sizeof *seg_rc) : NULL;
    if (rc == GB_OK && seg_rc == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK) {
        seg_job sj = { j, sa, theta0, M, hop, seg, seg_rc };
        gb_parallel_for(nseg, gb_threads(), seg_one, &sj);
        for (size_t s = 0; s < nseg; s++)
            if (seg_rc[s] != GB_OK) {
                rc = segment_times(j, sa, theta0, M, hop, &seg[s]);
                break;
            }
    }
    free(seg_rc);
    j->seg = seg;
    j->n_seg = nseg;
    free(rev);
    free(map_d);
    return rc;
}

static void free_segments(order_job *j, segment *seg)
{
    free(j->times);
    j->times = NULL;
    free(seg);
    for (size_t k = 1; j->maps != NULL && k < j->n_maps; k++)
        gb_ordermap_destroy(j->maps[k]);
    free(j->maps);
}

static int select_channels(const map_input *in, const gb_chain_options *co, int **idx, size_t *n);

static gb_ordermap_result *order_map_threads(const map_input *in, const gb_ordermap_run_options *opt,
                                             size_t W);

/* the map on opt->threads throughout (common/threads.h: the grid's times too) */
static gb_ordermap_result *order_map(const map_input *in, const gb_ordermap_run_options *opt, size_t W)
{
    const int saved = gb_threads_set(opt->threads);
    gb_ordermap_result *r = order_map_threads(in, opt, W);
    gb_threads_set(saved);
    return r;
}

static gb_ordermap_result *order_map_threads(const map_input *in, const gb_ordermap_run_options *opt,
                                             size_t W)
{
    int *idx = NULL;
    size_t nc = 0;
    if (select_channels(in, &opt->chain, &idx, &nc) != GB_OK)
        return NULL;
    gb_channel c0;
    input_channel(in, (size_t)idx[0], &c0);
    size_t len = c0.length;
    for (size_t i = 1; i < nc; i++) {
        gb_channel c;
        input_channel(in, (size_t)idx[i], &c);
        if (c.sample_rate != c0.sample_rate) {
            gb_error_set(GB_EINVAL, "order map: channel '%s' at %g Hz, '%s' at %g Hz: map channels of one "
                                    "rate at a time (--channels)", c0.name, c0.sample_rate, c.name, c.sample_rate);
            free(idx);
            return NULL;
        }
        len = c.length < len ? c.length : len;
    }
    const double fs = c0.sample_rate, margin = gb_resampler_margin(fs, 0.0);
    const double t_end = len > 0 ? (double)(len - 1) / fs : 0.0;
    /* the reference and its whole revolutions as the chain chooses them for these
     * channels (its span rule with their interpolation margin), no channel resampled */
    gb_chain_options co = opt->chain;
    const char *none[1] = { NULL };
    co.channels = none;
    co.n_channels = 0;
    co.samples_per_rev = 4;
    co.keep_angle_signals = 0;
    co.drop_time_grid = 1;
    co.max_speed_variation = INFINITY;
    if (co.jobs == 0)
        co.jobs = opt->threads;   /* the tach's read and edges: the map's threads */
    if (!(opt->chain.from_s < t_end)) {
        gb_error_set(GB_EINVAL, "the analysed span starts at %g s, beyond the end of the recording (%.6g s)",
                     opt->chain.from_s, t_end);
        free(idx);
        return NULL;
    }
    co.from_s = fmax(opt->chain.from_s, margin);
    co.to_s = fmin(opt->chain.to_s, t_end - margin);
    gb_chain_result *ch = !(co.to_s > co.from_s) ? NULL
        : in->rec != NULL ? gb_chain_run(in->rec, &co) : gb_chain_run_file(in->path, in->ropt, &co);
    if (ch == NULL) {
        if (!(co.to_s > co.from_s))
            gb_error_set(GB_EDATA, "the channels are too short for one whole revolution (%.6g s)", t_end);
        free(idx);
        return NULL;
    }
    const double fmin_rps = slowest_rev_per_s(ch->tach, ch->first_edge_s, ch->last_edge_s);
    double need = GB_CHAIN_RECON_TOP * fs / (GB_CHAIN_SPEED_SAFETY * fmin_rps) + opt->orders_max + 1.0;
    need = fmax(need, 2.0 * (opt->orders_max + 1.0));
    if (opt->chain.samples_per_rev > 0)
        need = fmax(need, (double)opt->chain.samples_per_rev);
    gb_ordermap_result *r = NULL;
    gb_ordermap *m = NULL;
    double *frpm = NULL, *theta = NULL, *tt = NULL;
    int rc = GB_OK;
    if (!(fmin_rps > 0.0) || !(need <= (double)(1u << 22)))
        rc = gb_error_set(GB_EDATA, "tach channel '%s': the shaft turns at %.4g rpm at the slowest, too slow "
                                    "to map a %g Hz channel", opt->chain.tach, 60.0 * fmin_rps, fs);
    const size_t M = rc == GB_OK ? gb_chain_fft_size_at_least((size_t)ceil(need)) : 0, R = ch->revolutions;
    gb_ordermap_options mo;
    gb_ordermap_options_init(&mo);
    mo.samples_per_rev = M;
    mo.window_revs = W;
    mo.overlap = opt->overlap;
    mo.orders_max = opt->orders_max;
    mo.rpm_step = opt->rpm_step;
    size_t hop = 0, nf = 0;
    if (rc == GB_OK && R < W)
        rc = gb_error_set(GB_EDATA, "order map: %zu whole revolution%s, fewer than one frame of %zu (order "
                                    "resolution 1/%zu): give a coarser resolution or a longer record",
                          R, R == 1 ? "" : "s", W, W);
    if (rc == GB_OK && R > SIZE_MAX / sizeof(double) / M)
        rc = gb_error_set(GB_ENOMEM, "order map: %zu revolutions of %zu points are too many", R, M);
    if (rc == GB_OK) {
        nf = gb_ordermap_frame_count(&mo, R, &hop);
        frpm = malloc((nf > 0 ? nf : 1) * sizeof *frpm);
        theta = malloc(3 * (nf > 0 ? nf : 1) * sizeof *theta);
        tt = malloc(3 * (nf > 0 ? nf : 1) * sizeof *tt);
        if (frpm == NULL || theta == NULL || tt == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    const gb_shaft_angle *sa = gb_tach_shaft_angle(ch->tach);
    if (rc == GB_OK) {
        /* each frame's first angle, centre and end (W revolutions on), ascending */
        for (size_t f = 0; f < nf; f++) {
            double a0 = ch->theta_start + 2.0 * M_PI * (double)(f * hop) / (double)M;
            theta[3 * f] = a0;
            theta[3 * f + 1] = a0 + M_PI * (double)W;
            theta[3 * f + 2] = a0 + 2.0 * M_PI * (double)W;
        }
        /* the three angles of successive frames interleave: time them one frame at a time */
        for (size_t f = 0; rc == GB_OK && f < nf; f++)
            rc = gb_shaft_angle_times(sa, theta + 3 * f, 3, tt + 3 * f);
        for (size_t f = 0; rc == GB_OK && f < nf; f++)
            frpm[f] = 60.0 * (double)W / (tt[3 * f + 2] - tt[3 * f]);
    }
    if (rc == GB_OK && (m = gb_ordermap_create(&mo, R, frpm, nf)) == NULL)
        rc = gb_error_code();
    if (rc == GB_OK && (r = result_new(nc)) == NULL)
        rc = gb_error_code();
    if (rc == GB_OK)
        rc = take_axes(r, m);
    if (rc == GB_OK) {
        r->samples_per_rev = M;
        r->window_revs = W;
        r->revolutions = R;
        r->overlap = opt->overlap;
        r->fs = 0.0;
        r->first_edge_s = ch->first_edge_s;
        r->last_edge_s = ch->last_edge_s;
        r->min_rpm = ch->min_rpm;
        r->max_rpm = ch->max_rpm;
        r->mean_rpm = ch->mean_rpm;
        for (size_t f = 0; f < nf; f++)
            r->frame_time_s[f] = tt[3 * f + 1];
        for (size_t i = 0; i < nc && rc == GB_OK; i++) {
            gb_channel c;
            input_channel(in, (size_t)idx[i], &c);
            r->channels[i].name = dup_or_empty(c.name);
            r->channels[i].unit = dup_or_empty(c.unit);
            if (r->channels[i].name == NULL || r->channels[i].unit == NULL)
                rc = gb_error_set(GB_ENOMEM, "out of memory");
        }
    }
    if (rc == GB_OK) {
        /* the segments' grids, once: every thread's resamplers read them */
        order_job j = { .in = in, .idx = idx, .r = r, .global = m, .nf = nf, .L = r->n_axis, .fs = fs,
                        .len = len };
        segment *seg = NULL;
        double floor_need = fmax(2.0 * (opt->orders_max + 1.0), (double)opt->chain.samples_per_rev);
        rc = plan_segments(&j, ch->tach, ch->first_edge_s, ch->theta_start, R, M, W, hop, &mo, frpm, m,
                           floor_need, opt->orders_max, &seg);
        if (rc == GB_OK)
            rc = order_channels(&j, opt->threads);
        free_segments(&j, seg);
    }
    if (rc == GB_OK) {
        r->tach = ch->tach;
        ch->tach = NULL;
    }
    free(frpm);
    free(theta);
    free(tt);
    free(idx);
    gb_ordermap_destroy(m);
    gb_chain_result_destroy(ch);
    if (rc != GB_OK) {
        gb_ordermap_result_destroy(r);
        return NULL;
    }
    return r;
}

/* the channels a map takes: the named ones, or every channel with no ppr that is not
 * the reference */
static int select_channels(const map_input *in, const gb_chain_options *co, int **idx, size_t *n)
{
    size_t total = input_count(in), k = 0;
    int *out = malloc((total + co->n_channels + 1) * sizeof *out);
    if (out == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    if (co->channels != NULL) {
        for (size_t i = 0; i < co->n_channels; i++) {
            int j = co->channels[i] != NULL ? input_find(in, co->channels[i]) : -1;
            if (j < 0) {
                free(out);
                return gb_error_set(GB_ENOTFOUND, "no channel named '%s'",
                                    co->channels[i] != NULL ? co->channels[i] : "(null)");
            }
            for (size_t p = 0; p < k; p++) {
                if (out[p] == j) {
                    free(out);
                    return gb_error_set(GB_EINVAL, "channel '%s' is listed twice", co->channels[i]);
                }
            }
            out[k++] = j;
        }
    } else {
        for (size_t i = 0; i < total; i++) {
            gb_channel c;
            if (input_channel(in, i, &c) == GB_OK && c.ppr == 0 &&
                (co->tach == NULL || strcmp(c.name, co->tach) != 0))
                out[k++] = (int)i;
        }
    }
    if (k == 0) {
        free(out);
        return gb_error_set(GB_EINVAL, "order map: no channel to map");
    }
    *idx = out;
    *n = k;
    return GB_OK;
}

static gb_ordermap_result *frequency_map(const gb_recording *rec, const gb_ordermap_run_options *opt)
{
    int *idx = NULL;
    size_t nc = 0;
    const map_input in = { rec, NULL, NULL, NULL, 1 };
    if (select_channels(&in, &opt->chain, &idx, &nc) != GB_OK)
        return NULL;
    gb_channel c0;
    gb_recording_channel(rec, (size_t)idx[0], &c0);
    size_t len = c0.length;
    for (size_t i = 1; i < nc; i++) {
        gb_channel c;
        gb_recording_channel(rec, (size_t)idx[i], &c);
        if (c.sample_rate != c0.sample_rate) {
            gb_error_set(GB_EINVAL, "frequency map: channel '%s' at %g Hz, '%s' at %g Hz: map channels of one "
                                    "rate at a time (--channels)", c0.name, c0.sample_rate, c.name, c.sample_rate);
            free(idx);
            return NULL;
        }
        len = c.length < len ? c.length : len;
    }
    /* the reference and its analysed revolutions, as the chain builds them: the chain on
     * the first channel at 4 samples per revolution (what it costs: that channel's
     * interpolation) */
    gb_chain_options co = opt->chain;
    const char *first[1] = { c0.name };
    co.channels = first;
    co.n_channels = 1;
    co.samples_per_rev = 4;
    co.keep_angle_signals = 0;
    co.drop_time_grid = 1;
    co.max_speed_variation = INFINITY;
    gb_chain_result *ch = gb_chain_run(rec, &co);
    if (ch == NULL) {
        free(idx);
        return NULL;
    }
    const double fs = c0.sample_rate;
    gb_freqmap_options fo;
    gb_freqmap_options_init(&fo);
    fo.fs = fs;
    if (opt->resolution_hz > 0.0) {
        double nf = ceil(fs / opt->resolution_hz - 1e-9);
        fo.frame = nf < 4.0 ? 4 : (nf > (double)(1u << 30) ? (size_t)1 << 30 : (size_t)nf);
        fo.frame += fo.frame % 2;
    }
    fo.overlap = opt->overlap;
    fo.max_frequency_hz = opt->max_frequency_hz;
    fo.rpm_step = opt->rpm_step;
    /* the samples within the analysed revolutions, where the speed is known */
    double a = ceil(ch->first_edge_s * fs), b = floor(ch->last_edge_s * fs);
    size_t i0 = a > 0.0 ? (size_t)a : 0, i1 = b < (double)len - 1.0 ? (size_t)b : len - 1;
    size_t n = i1 >= i0 ? i1 - i0 + 1 : 0, hop = 0;
    size_t nf = gb_freqmap_frame_count(&fo, n, &hop);
    double *frpm = malloc((nf > 0 ? nf : 1) * sizeof *frpm);
    gb_ordermap *m = NULL;
    gb_ordermap_result *r = NULL;
    const double **y = NULL;
    int rc = frpm == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
    const gb_shaft_angle *sa = gb_tach_shaft_angle(ch->tach);
    for (size_t f = 0; rc == GB_OK && f < nf; f++)
        frpm[f] = gb_shaft_angle_speed(sa, ((double)(i0 + f * hop) + 0.5 * (double)fo.frame) / fs) * 60.0 /
                  (2.0 * M_PI);
    if (rc == GB_OK) {
        m = gb_ordermap_create_frequency(&fo, n, frpm, nf);
        r = m != NULL ? result_new(nc) : NULL;
        rc = r == NULL ? gb_error_code() : take_axes(r, m);
    }
    if (rc == GB_OK && (y = malloc(nc * sizeof *y)) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK) {
        r->frequency = 1;
        r->fs = fs;
        r->overlap = opt->overlap;
        r->first_edge_s = ch->first_edge_s;
        r->last_edge_s = ch->last_edge_s;
        r->min_rpm = ch->min_rpm;
        r->max_rpm = ch->max_rpm;
        r->mean_rpm = ch->mean_rpm;
        r->revolutions = ch->revolutions;
        for (size_t f = 0; f < nf; f++)
            r->frame_time_s[f] = ((double)(i0 + f * hop) + 0.5 * (double)fo.frame) / fs;
        for (size_t i = 0; i < nc && rc == GB_OK; i++) {
            gb_channel c;
            gb_recording_channel(rec, (size_t)idx[i], &c);
            r->channels[i].name = dup_or_empty(c.name);
            r->channels[i].unit = dup_or_empty(c.unit);
            if (r->channels[i].name == NULL || r->channels[i].unit == NULL)
                rc = gb_error_set(GB_ENOMEM, "out of memory");
            y[i] = c.data + i0;
        }
    }
    if (rc == GB_OK)
        rc = map_channels(r, m, y, opt->threads);
    if (rc == GB_OK) {
        r->tach = ch->tach;
        ch->tach = NULL;
    }
    free(y);
    free(frpm);
    free(idx);
    gb_ordermap_destroy(m);
    gb_chain_result_destroy(ch);
    if (rc != GB_OK) {
        gb_ordermap_result_destroy(r);
        return NULL;
    }
    return r;
}

gb_ordermap_result *gb_ordermap_run(const gb_recording *rec, const gb_ordermap_run_options *opt)
{
    size_t W = 0;
    if (rec == NULL) {
        gb_error_set(GB_EINVAL, "order map: NULL recording");
        return NULL;
    }
    if (check_options(opt, &W) != GB_OK)
        return NULL;
    const map_input in = { rec, NULL, NULL, NULL, 1 };
    return opt->frequency ? frequency_map(rec, opt) : order_map(&in, opt, W);
}

gb_ordermap_result *gb_ordermap_run_file(const char *path, const gb_read_options *ropt,
                                         const gb_ordermap_run_options *opt)
{
    size_t W = 0;
    if (path == NULL) {
        gb_error_set(GB_EINVAL, "order map: NULL path");
        return NULL;
    }
    if (check_options(opt, &W) != GB_OK)
        return NULL;
    /* the tach and the selected channels are read whole (an HDF5 recording's other
     * channels not at all) */
    gb_read_options ro;
    if (ropt != NULL)
        ro = *ropt;
    else
        memset(&ro, 0, sizeof ro);
    const char **load = NULL;
    char **listed = NULL;   /* the file's names of the default selection */
    size_t n_listed = 0;
    const char *const *want = opt->chain.channels;
    size_t n_want = opt->chain.n_channels;
    if (want == NULL && opt->chain.tach != NULL) {
        /* the default selection (no ppr, not the tach) from the file's descriptions, so
         * that the other pulse channels are not read */
        gb_recording_file *f = gb_recording_file_open(path, &ro);
        if (f == NULL)
            return NULL;
        size_t total = gb_recording_file_count(f);
        listed = calloc(total + 1, sizeof *listed);
        int rc = listed == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : GB_OK;
        for (size_t i = 0; rc == GB_OK && i < total; i++) {
            gb_channel c;
            if ((rc = gb_recording_file_channel(f, i, &c)) != GB_OK)
                break;
            if (c.ppr == 0 && strcmp(c.name, opt->chain.tach) != 0) {
                if ((listed[n_listed] = malloc(strlen(c.name) + 1)) == NULL)
                    rc = gb_error_set(GB_ENOMEM, "out of memory");
                else
                    strcpy(listed[n_listed++], c.name);
            }
        }
        gb_recording_file_close(f);
        if (rc != GB_OK) {
            for (size_t i = 0; i < n_listed; i++)
                free(listed[i]);
            free(listed);
            return NULL;
        }
        want = (const char *const *)listed;
        n_want = n_listed;
    }
    if (want != NULL && opt->chain.tach != NULL) {
        load = malloc((n_want + 1) * sizeof *load);
        if (load == NULL) {
            gb_error_set(GB_ENOMEM, "out of memory");
            for (size_t i = 0; i < n_listed; i++)
                free(listed[i]);
            free(listed);
            return NULL;
        }
        size_t k = 0;
        load[k++] = opt->chain.tach;
        for (size_t i = 0; i < n_want; i++) {
            int dup = want[i] == NULL;
            for (size_t p = 0; p < k && !dup; p++)
                dup = strcmp(load[p], want[i]) == 0;
            if (!dup)
                load[k++] = want[i];
        }
        ro.channels = load;
        ro.n_channels = k;
    }
    gb_ordermap_result *r = NULL;
    if (opt->frequency) {
        gb_recording *rec = gb_recording_read(path, &ro);
        if (rec != NULL)
            r = frequency_map(rec, opt);
        gb_recording_destroy(rec);
    } else {
        /* the order map reads each channel when a thread takes it, into that thread's
         * buffer; the chain reads the tach */
        gb_recording_file *f = gb_recording_file_open(path, &ro);
        const map_input in = { NULL, f, path, ropt,
                               f != NULL && gb_recording_stream_concurrent(gb_recording_file_stream(f)) };
        if (f != NULL)
            r = order_map(&in, opt, W);
        gb_recording_file_close(f);
    }
    free(load);
    for (size_t i = 0; i < n_listed; i++)
        free(listed[i]);
    free(listed);
    return r;
}
