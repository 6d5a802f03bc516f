/* Maps over changing speed (docs/orders.md): the rpm-order map of an angle-domain
 * signal and the rpm-frequency map of a time signal, one frame at a time: Hann window,
 * FFTW r2c, single-sided peak amplitudes with the window's coherent gain corrected,
 * frames of one speed bin power averaged. Both maps are the same object; they differ
 * in where the frames' speeds come from and in the unit of the axis. */
#include "gearbench/ordermap.h"
#include "gearbench/error.h"

#include <fftw3.h>

#include "fftw_plan.h"
#include <math.h>
#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct gb_ordermap {
    size_t frame, hop, n_in;          /* N, hop, samples read */
    size_t n_frames;
    double *frame_rpm;                /* [n_frames] */
    size_t *frame_bin;                /* [n_frames] row of each frame */
    size_t n_bins;
    double *bin_rpm;                  /* [n_bins] centres */
    size_t *bin_frames;               /* [n_bins] */
    double rpm_step;
    size_t n_lines;
    double *axis;                     /* [n_lines] */
    double *window;                   /* [N] periodic Hann */
    double scale;                     /* 2 / sum(w): peak amplitude per |X_k| */
    fftw_plan plan;
};

struct gb_ordermap_work {
    const gb_ordermap *map;
    double *in;                       /* [N] */
    fftw_complex *out;                /* [N/2 + 1] */
    double *power;                    /* [n_bins n_lines] sums of squares */
};

void gb_ordermap_options_init(gb_ordermap_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    opt->samples_per_rev = 1024;
    opt->window_revs = 4;
    opt->overlap = 0.5;
    opt->orders_max = 50.0;
    opt->rpm_step = 0.0;
}

void gb_freqmap_options_init(gb_freqmap_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    opt->fs = 0.0;
    opt->frame = 4096;
    opt->overlap = 0.5;
    opt->max_frequency_hz = 0.0;
    opt->rpm_step = 0.0;
}

void gb_ordermap_destroy(gb_ordermap *m)
{
    if (m == NULL)
        return;
    gb_fftw_destroy(m->plan);
    free(m->frame_rpm);
    free(m->frame_bin);
    free(m->bin_rpm);
    free(m->bin_frames);
    free(m->axis);
    fftw_free(m->window);
    free(m);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* 1, 2 or 5 times a power of ten, >= x */
static double nice_up(double x)
{
    double p = pow(10.0, floor(log10(x)));
    const double m[4] = { 1.0, 2.0, 5.0, 10.0 };
    for (int i = 0; i < 4; i++)
        if (m[i] * p >= x * (1.0 - 1e-12))
            return m[i] * p;
    return 10.0 * p;
}

/* docs/orders.md "Speed bins": the automatic step */
static double auto_step(const double *rpm, size_t n)
{
    double lo = rpm[0], hi = rpm[0];
    for (size_t i = 1; i < n; i++) {
        lo = fmin(lo, rpm[i]);
        hi = fmax(hi, rpm[i]);
    }
    double step = (hi - lo) / 50.0;
    if (n >= 2) {
        double *d = malloc((n - 1) * sizeof *d);
        if (d != NULL) {
            for (size_t i = 0; i + 1 < n; i++)
                d[i] = fabs(rpm[i + 1] - rpm[i]);
            qsort(d, n - 1, sizeof *d, cmp_double);
            step = fmax(step, d[(n - 1) / 2]);
            free(d);
        }
    }
    return step < 1.0 ? 1.0 : nice_up(step);
}

/* bins: the non-empty ones, ascending */
static int place_frames(gb_ordermap *m, double rpm_step)
{
    m->rpm_step = rpm_step > 0.0 ? rpm_step : auto_step(m->frame_rpm, m->n_frames);
    long long lo = LLONG_MAX, hi = LLONG_MIN;
    long long *idx = malloc(m->n_frames * sizeof *idx);
    if (idx == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t f = 0; f < m->n_frames; f++) {
        double b = floor(m->frame_rpm[f] / m->rpm_step + 0.5);
        if (!(fabs(b) < 1e15)) {
            free(idx);
            return gb_error_set(GB_EINVAL, "order map: %g rpm in bins of %g rpm: too many bins",
                                m->frame_rpm[f], m->rpm_step);
        }
        idx[f] = (long long)b;
        lo = idx[f] < lo ? idx[f] : lo;
        hi = idx[f] > hi ? idx[f] : hi;
    }
    if ((unsigned long long)(hi - lo) >= (unsigned long long)m->n_frames * 1000ull + 1000000ull) {
        free(idx);
        return gb_error_set(GB_EINVAL, "order map: speeds %lld to %lld bins of %g rpm apart: give a "
                                       "larger rpm step", lo, hi, m->rpm_step);
    }
    size_t span = (size_t)(hi - lo) + 1;
    size_t *count = calloc(span, sizeof *count), *row = malloc(span * sizeof *row);
    m->frame_bin = malloc(m->n_frames * sizeof *m->frame_bin);
    if (count == NULL || row == NULL || m->frame_bin == NULL) {
        free(idx);
        free(count);
        free(row);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t f = 0; f < m->n_frames; f++)
        count[idx[f] - lo]++;
    size_t nb = 0;
    for (size_t i = 0; i < span; i++)
        if (count[i] > 0)
            row[i] = nb++;
    m->n_bins = nb;
    m->bin_rpm = malloc(nb * sizeof *m->bin_rpm);
    m->bin_frames = malloc(nb * sizeof *m->bin_frames);
    if (m->bin_rpm == NULL || m->bin_frames == NULL) {
        free(idx);
        free(count);
        free(row);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < span; i++) {
        if (count[i] > 0) {
            m->bin_rpm[row[i]] = (double)((long long)i + lo) * m->rpm_step;
            m->bin_frames[row[i]] = count[i];
        }
    }
    for (size_t f = 0; f < m->n_frames; f++)
        m->frame_bin[f] = row[idx[f] - lo];
    free(idx);
    free(count);
    free(row);
    return GB_OK;
}

/* the window, the axis and the plan for frames of N samples, n_lines lines spaced dx */
static int plan_frames(gb_ordermap *m, size_t n_lines, double dx)
{
    const size_t N = m->frame;
    m->n_lines = n_lines;
    m->axis = malloc(n_lines * sizeof *m->axis);
    m->window = fftw_malloc(N * sizeof *m->window);
    double *in = fftw_malloc(N * sizeof *in);
    fftw_complex *out = fftw_malloc((N / 2 + 1) * sizeof *out);
    if (m->axis == NULL || m->window == NULL || in == NULL || out == NULL) {
        fftw_free(in);
        fftw_free(out);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t j = 0; j < n_lines; j++)
        m->axis[j] = (double)j * dx;
    /* periodic Hann: sum w = N/2 exactly, so that a line on the grid reads its amplitude */
    double sum = 0.0;
    for (size_t i = 0; i < N; i++) {
        m->window[i] = 0.5 - 0.5 * cos(2.0 * M_PI * (double)i / (double)N);
        sum += m->window[i];
    }
    m->scale = 2.0 / sum;
    m->plan = gb_fftw_plan_r2c((int)N, in, out);
    fftw_free(in);
    fftw_free(out);
    if (m->plan == NULL)
        return gb_error_set(GB_ENOMEM, "order map: cannot plan an FFT of %zu points", N);
    return GB_OK;
}

static size_t hop_of(size_t N, double overlap)
{
    double h = floor((double)N * (1.0 - overlap) + 0.5);
    return h < 1.0 ? 1 : (size_t)h;
}

static int check_common(double overlap, double rpm_step)
{
    if (!(overlap >= 0.0 && overlap <= 0.95))
        return gb_error_set(GB_EINVAL, "order map: overlap %g is not in [0, 0.95]", overlap);
    if (!(rpm_step >= 0.0) || !isfinite(rpm_step))
        return gb_error_set(GB_EINVAL, "order map: rpm step %g is not a finite number >= 0", rpm_step);
    return GB_OK;
}

static int check_speeds(const double *frame_rpm, size_t n_frames, size_t want)
{
    if (frame_rpm == NULL || n_frames != want)
        return gb_error_set(GB_EINVAL, "order map: %zu frame speeds for %zu frames", n_frames, want);
    for (size_t f = 0; f < n_frames; f++)
        if (!(frame_rpm[f] > 0.0) || !isfinite(frame_rpm[f]))
            return gb_error_set(GB_EINVAL, "order map: the speed of frame %zu (%g rpm) is not a finite number > 0",
                                f, frame_rpm[f]);
    return GB_OK;
}

static int check_orders(const gb_ordermap_options *opt)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "order map: NULL argument");
    const size_t S = opt->samples_per_rev, W = opt->window_revs;
    if (S < 4 || S % 2 != 0 || S > (1u << 24))
        return gb_error_set(GB_EINVAL, "order map: samples per revolution must be even, in [4, 2^24], not %zu", S);
    if (W < 1 || W > (1u << 30) / S)
        return gb_error_set(GB_EINVAL, "order map: %zu revolutions per frame of %zu samples: give 1 to %zu", W, S,
                            (size_t)(1u << 30) / S);
    if (!(opt->orders_max > 0.0 && opt->orders_max < (double)S / 2.0))
        return gb_error_set(GB_EINVAL, "order map: highest order %g is not in (0, S/2 = %zu)", opt->orders_max,
                            S / 2);
    return check_common(opt->overlap, opt->rpm_step);
}

size_t gb_ordermap_frame_count(const gb_ordermap_options *opt, size_t revolutions, size_t *hop)
{
    if (opt == NULL || opt->samples_per_rev < 4 || opt->window_revs < 1 || !(opt->overlap >= 0.0) ||
        !(opt->overlap <= 0.95) || revolutions < opt->window_revs ||
        revolutions > SIZE_MAX / opt->samples_per_rev || opt->window_revs > (1u << 30) / opt->samples_per_rev)
        return 0;
    const size_t N = opt->window_revs * opt->samples_per_rev, h = hop_of(N, opt->overlap);
    if (hop != NULL)
        *hop = h;
    return (revolutions * opt->samples_per_rev - N) / h + 1;
}

gb_ordermap *gb_ordermap_create(const gb_ordermap_options *opt, size_t revolutions, const double *frame_rpm,
                                size_t n_frames)
{
    if (check_orders(opt) != GB_OK)
        return NULL;
    const size_t S = opt->samples_per_rev, W = opt->window_revs;
    if (revolutions < W) {
        gb_error_set(GB_EDATA, "order map: %zu whole revolution%s, fewer than one frame of %zu (order "
                               "resolution 1/%zu): give a coarser resolution or a longer record",
                     revolutions, revolutions == 1 ? "" : "s", W, W);
        return NULL;
    }
    if (revolutions > SIZE_MAX / S) {
        gb_error_set(GB_EINVAL, "order map: %zu revolutions of %zu samples overflow", revolutions, S);
        return NULL;
    }
    size_t hop = 0, want = gb_ordermap_frame_count(opt, revolutions, &hop);
    if (check_speeds(frame_rpm, n_frames, want) != GB_OK)
        return NULL;
    gb_ordermap *m = calloc(1, sizeof *m);
    if (m == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    m->frame = W * S;
    m->hop = hop;
    m->n_in = revolutions * S;
    m->n_frames = n_frames;
    m->frame_rpm = malloc(n_frames * sizeof *m->frame_rpm);
    if (m->frame_rpm == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        gb_ordermap_destroy(m);
        return NULL;
    }
    memcpy(m->frame_rpm, frame_rpm, n_frames * sizeof *frame_rpm);
    size_t lines = (size_t)floor(opt->orders_max * (double)W + 1e-9) + 1;
    if (place_frames(m, opt->rpm_step) != GB_OK || plan_frames(m, lines, 1.0 / (double)W) != GB_OK) {
        gb_ordermap_destroy(m);
        return NULL;
    }
    return m;
}

static int check_freq(const gb_freqmap_options *opt)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "frequency map: NULL options");
    if (!(opt->fs > 0.0) || !isfinite(opt->fs))
        return gb_error_set(GB_EINVAL, "frequency map: sample rate %g Hz is not a finite number > 0", opt->fs);
    if (opt->frame < 4 || opt->frame % 2 != 0 || opt->frame > (1u << 30))
        return gb_error_set(GB_EINVAL, "frequency map: frame of %zu samples is not even in [4, 2^30]",
                            opt->frame);
    if (!isfinite(opt->max_frequency_hz))
        return gb_error_set(GB_EINVAL, "frequency map: highest frequency is not finite");
    return check_common(opt->overlap, opt->rpm_step);
}

size_t gb_freqmap_frame_count(const gb_freqmap_options *opt, size_t n, size_t *hop)
{
    if (opt == NULL || opt->frame < 4 || opt->frame % 2 != 0 || !(opt->overlap >= 0.0 && opt->overlap <= 0.95))
        return 0;
    size_t h = hop_of(opt->frame, opt->overlap);
    if (hop != NULL)
        *hop = h;
    return n < opt->frame ? 0 : (n - opt->frame) / h + 1;
}

gb_ordermap *gb_ordermap_create_frequency(const gb_freqmap_options *opt, size_t n, const double *frame_rpm,
                                          size_t n_frames)
{
    if (check_freq(opt) != GB_OK)
        return NULL;
    if (n < opt->frame) {
        gb_error_set(GB_EDATA, "frequency map: %zu samples, fewer than one frame of %zu (resolution %g Hz): "
                               "give a coarser resolution or a longer record", n, opt->frame,
                     opt->fs / (double)opt->frame);
        return NULL;
    }
    size_t hop = 0, want = gb_freqmap_frame_count(opt, n, &hop);
    if (check_speeds(frame_rpm, n_frames, want) != GB_OK)
        return NULL;
    gb_ordermap *m = calloc(1, sizeof *m);
    if (m == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    m->frame = opt->frame;
    m->hop = hop;
    m->n_in = n;
    m->n_frames = n_frames;
    m->frame_rpm = malloc(n_frames * sizeof *m->frame_rpm);
    if (m->frame_rpm == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        gb_ordermap_destroy(m);
        return NULL;
    }
    memcpy(m->frame_rpm, frame_rpm, n_frames * sizeof *frame_rpm);
    const double df = opt->fs / (double)opt->frame;
    size_t lines = opt->frame / 2 + 1;
    if (opt->max_frequency_hz > 0.0 && opt->max_frequency_hz < opt->fs / 2.0)
        lines = (size_t)floor(opt->max_frequency_hz / df + 1e-9) + 1;
    if (place_frames(m, opt->rpm_step) != GB_OK || plan_frames(m, lines, df) != GB_OK) {
        gb_ordermap_destroy(m);
        return NULL;
    }
    return m;
}

void gb_ordermap_axis(const gb_ordermap *m, size_t *n_lines, const double **axis)
{
    if (n_lines != NULL)
        *n_lines = m != NULL ? m->n_lines : 0;
    if (axis != NULL)
        *axis = m != NULL ? m->axis : NULL;
}

void gb_ordermap_bins(const gb_ordermap *m, size_t *n_bins, const double **rpm, const size_t **frames,
                      double *rpm_step)
{
    if (n_bins != NULL)
        *n_bins = m != NULL ? m->n_bins : 0;
    if (rpm != NULL)
        *rpm = m != NULL ? m->bin_rpm : NULL;
    if (frames != NULL)
        *frames = m != NULL ? m->bin_frames : NULL;
    if (rpm_step != NULL)
        *rpm_step = m != NULL ? m->rpm_step : NAN;
}

void gb_ordermap_frames(const gb_ordermap *m, size_t *n_frames, const double **frame_rpm, size_t *frame_len,
                        size_t *hop)
{
    if (n_frames != NULL)
        *n_frames = m != NULL ? m->n_frames : 0;
    if (frame_rpm != NULL)
        *frame_rpm = m != NULL ? m->frame_rpm : NULL;
    if (frame_len != NULL)
        *frame_len = m != NULL ? m->frame : 0;
    if (hop != NULL)
        *hop = m != NULL ? m->hop : 0;
}

size_t gb_ordermap_input_length(const gb_ordermap *m)
{
    return m != NULL ? m->n_in : 0;
}

gb_ordermap_work *gb_ordermap_work_create(const gb_ordermap *m)
{
    if (m == NULL) {
        gb_error_set(GB_EINVAL, "order map: NULL map");
        return NULL;
    }
    gb_ordermap_work *w = calloc(1, sizeof *w);
    if (w != NULL) {
        w->map = m;
        w->in = fftw_malloc(m->frame * sizeof *w->in);
        w->out = fftw_malloc((m->frame / 2 + 1) * sizeof *w->out);
        w->power = malloc(m->n_bins * m->n_lines * sizeof *w->power);
    }
    if (w == NULL || w->in == NULL || w->out == NULL || w->power == NULL) {
        gb_ordermap_work_destroy(w);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    return w;
}

void gb_ordermap_work_destroy(gb_ordermap_work *w)
{
    if (w == NULL)
        return;
    fftw_free(w->in);
    fftw_free(w->out);
    free(w->power);
    free(w);
}

static void frame_power(const gb_ordermap *m, gb_ordermap_work *w, const double *x, double *p);

int gb_ordermap_execute(const gb_ordermap *m, gb_ordermap_work *w, const double *y, double *amplitude)
{
    if (m == NULL || w == NULL || y == NULL || amplitude == NULL)
        return gb_error_set(GB_EINVAL, "order map: NULL argument");
    if (w->map != m)
        return gb_error_set(GB_EINVAL, "order map: a work object of another map");
    for (size_t i = 0; i < m->n_in; i++)
        if (!isfinite(y[i]))
            return gb_error_set(GB_EDATA, "order map: signal has %s at sample %zu", isnan(y[i]) ? "NaN" : "Inf", i);
    const size_t L = m->n_lines;
    memset(w->power, 0, m->n_bins * L * sizeof *w->power);
    double *p1 = malloc(L * sizeof *p1);
    if (p1 == NULL)
        return gb_error_set(GB_ENOMEM, "order map: out of memory");
    for (size_t f = 0; f < m->n_frames; f++) {
        frame_power(m, w, y + f * m->hop, p1);
        double *p = w->power + m->frame_bin[f] * L;
        for (size_t j = 0; j < L; j++)
            p[j] += p1[j];
    }
    free(p1);
    for (size_t b = 0; b < m->n_bins; b++) {
        const double inv = 1.0 / (double)m->bin_frames[b];
        for (size_t j = 0; j < L; j++)
            amplitude[b * L + j] = sqrt(w->power[b * L + j] * inv);
    }
    return GB_OK;
}

/* one frame's squared amplitudes into p[n_lines], of the frame less its mean (a frame of
 * the order map is whole revolutions, so no order line contributes to the mean; the
 * signal's constant part then never leaks into the low orders through the window) */
static void frame_power(const gb_ordermap *m, gb_ordermap_work *w, const double *x, double *p)
{
    const size_t N = m->frame, L = m->n_lines;
    double sum = 0.0;
    for (size_t i = 0; i < N; i++)
        sum += x[i];
    const double mean = sum / (double)N;
    for (size_t i = 0; i < N; i++)
        w->in[i] = m->window[i] * (x[i] - mean);
    fftw_execute_dft_r2c(m->plan, w->in, w->out);
    for (size_t j = 0; j < L; j++) {
        /* one-sided: lines 0 and N/2 have no mirror image */
        double s = (j == 0 || 2 * j == N) ? 0.5 * m->scale : m->scale;
        double re = w->out[j][0] * s, im = w->out[j][1] * s;
        p[j] = re * re + im * im;
    }
    p[0] = mean * mean;   /* line 0: the frame's mean itself */
}

int gb_ordermap_execute_frames(const gb_ordermap *m, gb_ordermap_work *w, const double *y, size_t first,
                               size_t count, double *power)
{
    if (m == NULL || w == NULL || y == NULL || (power == NULL && count > 0))
        return gb_error_set(GB_EINVAL, "order map: NULL argument");
    if (w->map != m)
        return gb_error_set(GB_EINVAL, "order map: a work object of another map");
    if (first > m->n_frames || count > m->n_frames - first)
        return gb_error_set(GB_EINVAL, "order map: frames %zu to %zu of %zu", first, first + count, m->n_frames);
    const size_t n = count > 0 ? (count - 1) * m->hop + m->frame : 0;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(y[i]))
            return gb_error_set(GB_EDATA, "order map: signal has %s at sample %zu of frame %zu on",
                                isnan(y[i]) ? "NaN" : "Inf", i, first);
    for (size_t f = 0; f < count; f++)
        frame_power(m, w, y + f * m->hop, power + f * m->n_lines);
    return GB_OK;
}

const size_t *gb_ordermap_frame_bins(const gb_ordermap *m)
{
    return m != NULL ? m->frame_bin : NULL;
}
