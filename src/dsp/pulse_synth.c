/* Band-limited synthesis of a zebra-tape pulse train (docs/model.md, numerical bench;
 * the truth of the docs/tach.md edge tests): exact edge times from theta(t) by cubic Hermite
 * inversion, then the ideal square wave seen through a DAQ anti-alias filter (a
 * Kaiser-windowed sinc low-pass), built as a sum of filter step responses, one per edge:
 * O(n + edges * filter length). */
#include "gearbench/tach.h"
#include "gearbench/error.h"
#include "tach_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum {
    SYNTH_HALF = GB_PULSE_SYNTH_HALF_LENGTH, /* filter half-length, output samples */
    SYNTH_TABLE = 512                       /* step-response table points per sample */
};
#define SYNTH_BETA GB_PULSE_SYNTH_KAISER_BETA

void gb_pulse_synth_options_init(gb_pulse_synth_options *opt, int ppr)
{
    memset(opt, 0, sizeof *opt);
    opt->ppr = ppr;
    opt->stripe_angles = NULL;
    opt->duty = 0.5;
    opt->low = 0.0;
    opt->high = 5.0;
    opt->bandwidth = 0.9;
    opt->phase = 0.0;
}

/* h(tau) of the anti-alias filter, tau in output samples, unnormalised */
static double aa_impulse(double tau, double fc)
{
    double r = tau / SYNTH_HALF;
    if (fabs(r) >= 1.0)
        return 0.0;
    double x = 2.0 * fc * tau;
    double sinc = fabs(x) < 1e-12 ? 1.0 : sin(M_PI * x) / (M_PI * x);
    return 2.0 * fc * sinc * gb_bessel_i0(SYNTH_BETA * sqrt(1.0 - r * r)) / gb_bessel_i0(SYNTH_BETA);
}

typedef struct step_table {
    double *s, *ds;   /* S(tau) and dS/dtau on tau = i / SYNTH_TABLE, i <= len - 1 */
    size_t len;
} step_table;

static int step_table_build(step_table *st, double fc)
{
    static const double gx[5] = { -0.9061798459386640, -0.5384693101056831, 0.0,
                                  0.5384693101056831, 0.9061798459386640 };
    static const double gw[5] = { 0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                  0.4786286704993665, 0.2369268850561891 };
    st->len = (size_t)SYNTH_HALF * SYNTH_TABLE + 1;
    st->s = malloc(st->len * sizeof *st->s);
    st->ds = malloc(st->len * sizeof *st->ds);
    if (st->s == NULL || st->ds == NULL) {
        free(st->s);
        free(st->ds);
        st->s = st->ds = NULL;   /* the caller frees them again */
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    /* cumulative integral from 0: five-point Gauss-Legendre per cell is exact to
     * rounding for a kernel this smooth on 1/512-sample cells */
    const double dt = 1.0 / SYNTH_TABLE;
    double acc = 0.0;
    st->s[0] = 0.0;
    for (size_t i = 0; i + 1 < st->len; i++) {
        double a = (double)i * dt, sum = 0.0;
        for (int g = 0; g < 5; g++)
            sum += gw[g] * aa_impulse(a + 0.5 * dt * (1.0 + gx[g]), fc);
        acc += 0.5 * dt * sum;
        st->s[i + 1] = acc;
    }
    double norm = 2.0 * acc;   /* unit DC gain: the step ends exactly at 1 */
    for (size_t i = 0; i < st->len; i++) {
        st->ds[i] = aa_impulse((double)i * dt, fc) / norm;
        st->s[i] = 0.5 + st->s[i] / norm;
    }
    st->s[st->len - 1] = 1.0;
    return GB_OK;
}

static double step_eval(const step_table *st, double tau)
{
    double a = fabs(tau);
    if (a >= SYNTH_HALF)
        return tau > 0.0 ? 1.0 : 0.0;
    double x = a * SYNTH_TABLE;
    size_t i = (size_t)x;
    if (i > st->len - 2)
        i = st->len - 2;
    double u = x - (double)i, u2 = u * u, u3 = u2 * u;
    double m0 = st->ds[i] / SYNTH_TABLE, m1 = st->ds[i + 1] / SYNTH_TABLE;
    double v = st->s[i] * (2.0 * u3 - 3.0 * u2 + 1.0) + m0 * (u3 - 2.0 * u2 + u) +
               st->s[i + 1] * (3.0 * u2 - 2.0 * u3) + m1 * (u3 - u2);
    return tau >= 0.0 ? v : 1.0 - v;
}

static int check_options(const gb_pulse_synth_options *opt)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "pulse synthesis options are NULL");
    if (opt->ppr <= 0 || opt->ppr > 1000000)
        return gb_error_set(GB_EINVAL, "ppr must be in [1, 1000000], not %d", opt->ppr);
    if (!(opt->duty > 0.0 && opt->duty < 1.0))
        return gb_error_set(GB_EINVAL, "duty must be in (0, 1), not %g", opt->duty);
    if (!isfinite(opt->low) || !isfinite(opt->high) || opt->low == opt->high)
        return gb_error_set(GB_EINVAL, "pulse levels must be finite and distinct (low %g, high %g)",
                            opt->low, opt->high);
    if (!(opt->bandwidth > 0.0 && opt->bandwidth <= 1.0))
        return gb_error_set(GB_EINVAL, "bandwidth must be in (0, 1] of Nyquist, not %g", opt->bandwidth);
    if (!isfinite(opt->phase))
        return gb_error_set(GB_EINVAL, "phase is not finite");
    if (opt->stripe_angles != NULL) {
        const double *a = opt->stripe_angles;
        for (int j = 0; j < opt->ppr; j++)
            if (!isfinite(a[j]) || (j > 0 && !(a[j] > a[j - 1])))
                return gb_error_set(GB_EINVAL, "stripe angles must be finite and increasing (stripe %d)", j);
        if (!(a[opt->ppr - 1] < a[0] + 2.0 * M_PI))
            return gb_error_set(GB_EINVAL, "stripe angles must span less than one revolution");
    }
    return GB_OK;
}

/* The rising and falling angles of each stripe over one revolution, from the first
 * stripe's rising edge: pattern[2j] and pattern[2j + 1] (the whole synthesis and the
 * streamed one share it). */
static void stripe_pattern(const gb_pulse_synth_options *opt, double *pattern)
{
    const int ppr = opt->ppr;
    for (int j = 0; j < ppr; j++) {
        double a0, a1;
        if (opt->stripe_angles != NULL) {
            a0 = opt->stripe_angles[j] - opt->stripe_angles[0];
            a1 = j + 1 < ppr ? opt->stripe_angles[j + 1] - opt->stripe_angles[0] : 2.0 * M_PI;
        } else {
            a0 = 2.0 * M_PI * j / ppr;
            a1 = 2.0 * M_PI * (j + 1) / ppr;
        }
        pattern[2 * j] = a0;
        pattern[2 * j + 1] = a0 + opt->duty * (a1 - a0);
    }
}

int gb_pulse_synthesize(const double *theta, size_t n_theta, double theta_rate,
                        double *out, size_t n, double fs, const gb_pulse_synth_options *opt,
                        double **edge_times, size_t *n_edges)
{
    if (edge_times != NULL)
        *edge_times = NULL;
    if (n_edges != NULL)
        *n_edges = 0;
    int rc = check_options(opt);
    if (rc != GB_OK)
        return rc;
    if (theta == NULL || out == NULL || n == 0 || n_theta < 2)
        return gb_error_set(GB_EINVAL, "pulse synthesis needs >= 2 angle samples and an output buffer");
    if (!(theta_rate > 0.0) || !isfinite(theta_rate) || !(fs > 0.0) || !isfinite(fs))
        return gb_error_set(GB_EINVAL, "sample rates must be finite and > 0 (theta %g Hz, output %g Hz)",
                            theta_rate, fs);
    double t_theta_end = (double)(n_theta - 1) / theta_rate, t_out_end = (double)(n - 1) / fs;
    if (t_out_end > t_theta_end * (1.0 + 1e-12) + 1e-15)
        return gb_error_set(GB_EINVAL, "output (%.9g s) is longer than the angle record (%.9g s)",
                            t_out_end, t_theta_end);

    /* a shaft turning the negative way is read in its direction of rotation */
    double *neg = NULL;
    const double *th = theta;
    if (theta[n_theta - 1] < theta[0]) {
        neg = malloc(n_theta * sizeof *neg);
        if (neg == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t i = 0; i < n_theta; i++)
            neg[i] = -theta[i];
        th = neg;
    }
    gb_theta_curve curve;
    step_table st = { NULL, NULL, 0 };
    double *pattern = NULL, *times = NULL, *rising = NULL;
    if ((rc = gb_theta_curve_init(&curve, th, n_theta, theta_rate)) != GB_OK)
        goto done;
    if ((rc = step_table_build(&st, 0.5 * opt->bandwidth)) != GB_OK)
        goto done;

    /* one revolution of edges relative to the rising edge of stripe 0: rising at even
     * indices, falling at odd ones */
    const int ppr = opt->ppr;
    const size_t np = 2 * (size_t)ppr;
    if ((pattern = malloc(np * sizeof *pattern)) == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    stripe_pattern(opt, pattern);

    /* edges within the filter's reach of the output, on theta extended linearly */
    const double ext = (SYNTH_HALF + 2.0) / fs;
    double th_start = gb_theta_curve_eval(&curve, -ext);
    double th_end = gb_theta_curve_eval(&curve, t_out_end + ext);
    double x0 = th_start - opt->phase;
    double rev0 = floor(x0 / (2.0 * M_PI));
    double frac = x0 - 2.0 * M_PI * rev0;
    size_t m = 0;
    while (m < np && pattern[m] <= frac)
        m++;
    /* the level before the next edge: high after a rising (even) edge */
    int level = (m % 2) == 1;
    int first_level = level;
    double revs = (th_end - th_start) / (2.0 * M_PI) + 2.0;
    if (!(revs * (double)np < 4e9)) {
        rc = gb_error_set(GB_ENOMEM, "too many edges to synthesise (%.3g)", revs * (double)np);
        goto done;
    }
    size_t cap = (size_t)revs * np + np;
    if ((times = malloc(cap * sizeof *times)) == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    size_t ne = 0, cursor = 0;
    double rev = rev0;
    for (;;) {
        if (m == np) {
            m = 0;
            rev += 1.0;
        }
        double ang = opt->phase + 2.0 * M_PI * rev + pattern[m];
        if (ang > th_end || ne == cap)
            break;
        times[ne++] = gb_theta_curve_invert(&curve, ang, &cursor) * fs;   /* in samples */
        m++;
    }

    /* the ideal square wave at every sample, then each edge's band-limited correction */
    const double span = opt->high - opt->low;
    size_t e = 0;
    level = first_level;
    for (size_t k = 0; k < n; k++) {
        while (e < ne && times[e] <= (double)k) {
            level = !level;
            e++;
        }
        out[k] = opt->low + span * level;
    }
    size_t n_rising = 0;
    for (size_t q = 0; q < ne; q++) {
        /* the sign of edge q: edges alternate, starting with a rise if the wave was low */
        int rises = ((q % 2) == 0) == (first_level == 0);
        double sign = rises ? span : -span;
        double te = times[q];
        double lo = ceil(te - SYNTH_HALF), hi = floor(te + SYNTH_HALF);
        if (lo < 0.0)
            lo = 0.0;
        if (hi > (double)(n - 1))
            hi = (double)(n - 1);
        for (double kk = lo; kk <= hi; kk += 1.0) {
            double tau = kk - te;
            out[(size_t)kk] += sign * (step_eval(&st, tau) - (tau >= 0.0 ? 1.0 : 0.0));
        }
        if (rises && te >= 0.0 && te <= (double)(n - 1))
            n_rising++;
    }
    if (edge_times != NULL) {
        if ((rising = malloc((n_rising > 0 ? n_rising : 1) * sizeof *rising)) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        size_t r = 0;
        for (size_t q = 0; q < ne; q++) {
            int rises = ((q % 2) == 0) == (first_level == 0);
            if (rises && times[q] >= 0.0 && times[q] <= (double)(n - 1))
                rising[r++] = times[q] / fs;
        }
        *edge_times = rising;
        rising = NULL;
        if (n_edges != NULL)
            *n_edges = n_rising;
    } else if (n_edges != NULL) {
        *n_edges = n_rising;
    }
    rc = GB_OK;
done:
    free(neg);
    free(st.s);
    free(st.ds);
    free(pattern);
    free(times);
    free(rising);
    return rc;
}

/* ---- the same synthesis with theta a block at a time (gb_pulse_stream_*) ----
 * Every step of gb_pulse_synthesize in its order, on a window of theta (the curve's
 * off: the samples its slopes and inversion read) and a list of the edges still within
 * the filter's reach: an edge is timed once theta has passed its angle by 3 samples (its
 * bracket and the slopes' stencil), an output sample is final once the next edge to
 * come is more than the filter's half-length after it, and each sample is then the
 * ideal level plus every edge's correction in edge order, as the whole loop adds them. */
enum { STREAM_LAG = SYNTH_HALF + 8 };   /* final output samples trail theta by this */

struct gb_pulse_stream {
    gb_pulse_synth_options opt;
    size_t n_theta, n;
    double fs;
    step_table st;
    double *pattern;
    size_t np;
    /* theta: samples [off, got) in y[0, got - off) */
    double *y;
    size_t cap_y, off, got;
    double last;                /* the last sample pushed (the monotony check) */
    gb_theta_curve curve;
    int started;                /* the first edge's phase is set (slope0 known) */
    int ended;                  /* every theta sample pushed */
    size_t cursor, i_end;       /* the inversion's walk; the sample th_end is read at */
    /* the edge walk (gb_pulse_synthesize's m, rev, first_level) */
    size_t m;
    double rev;
    int first_level;
    double th_end;
    /* edges q0 .. q0 + ne - 1, in samples */
    double *te;
    size_t cap_e, ne, q0;
    /* output: samples [0, emitted) handed out; the level walk's next edge and level */
    size_t emitted, e_base;
    int level;
};

void gb_pulse_stream_destroy(gb_pulse_stream *s)
{
    if (s == NULL)
        return;
    free(s->st.s);
    free(s->st.ds);
    free(s->pattern);
    free(s->y);
    free(s->te);
    free(s);
}

gb_pulse_stream *gb_pulse_stream_create(size_t n_theta, double fs, size_t n,
                                        const gb_pulse_synth_options *opt)
{
    if (check_options(opt) != GB_OK)
        return NULL;
    if (n == 0 || n_theta < 3 || n_theta < n || !(fs > 0.0) || !isfinite(fs)) {
        gb_error_set(GB_EINVAL, "streamed pulse synthesis needs >= 3 angle samples, no fewer than "
                     "the %zu output samples, and a rate > 0 (%zu, %g Hz)", n, n_theta, fs);
        return NULL;
    }
    gb_pulse_stream *s = calloc(1, sizeof *s);
    if (s == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->opt = *opt;
    s->opt.stripe_angles = NULL;   /* the pattern below holds them */
    s->n_theta = n_theta;
    s->n = n;
    s->fs = fs;
    s->np = 2 * (size_t)opt->ppr;
    if (step_table_build(&s->st, 0.5 * opt->bandwidth) != GB_OK ||
        (s->pattern = malloc(s->np * sizeof *s->pattern)) == NULL) {
        if (s->pattern == NULL && s->st.s != NULL)
            gb_error_set(GB_ENOMEM, "out of memory");
        gb_pulse_stream_destroy(s);
        return NULL;
    }
    stripe_pattern(opt, s->pattern);
    s->curve = (gb_theta_curve){ .n = n_theta, .rate = fs, .y_first = INFINITY, .y_last = INFINITY };
    /* the sample eval(t_out_end + ext) starts its piece at, kept until the end */
    const double t_out_end = (double)(n - 1) / fs, ext = (SYNTH_HALF + 2.0) / fs;
    double se = (t_out_end + ext) * fs;
    s->i_end = se >= (double)(n_theta - 2) ? n_theta - 2 : (size_t)se;
    return s;
}

/* the first edge's place in the pattern, from the curve's start (slope0 known) */
static void stream_start(gb_pulse_stream *s)
{
    const double ext = (SYNTH_HALF + 2.0) / s->fs;
    double th_start = gb_theta_curve_eval(&s->curve, -ext);
    double x0 = th_start - s->opt.phase;
    double rev0 = floor(x0 / (2.0 * M_PI));
    double frac = x0 - 2.0 * M_PI * rev0;
    size_t m = 0;
    while (m < s->np && s->pattern[m] <= frac)
        m++;
    s->level = s->first_level = (m % 2) == 1;
    s->m = m;
    s->rev = rev0;
    s->started = 1;
}

static int push_time(gb_pulse_stream *s, double t)
{
    if (s->ne == s->cap_e) {
        /* drop the edges behind both the level walk and the filter's reach */
        size_t drop = 0;
        while (drop < s->ne && s->q0 + drop < s->e_base &&
               s->te[drop] + SYNTH_HALF < (double)s->emitted)
            drop++;
        if (drop > 0) {
            memmove(s->te, s->te + drop, (s->ne - drop) * sizeof *s->te);
            s->ne -= drop;
            s->q0 += drop;
        }
        if (s->ne == s->cap_e) {
            size_t cap = s->cap_e ? 2 * s->cap_e : 256;
            double *p = realloc(s->te, cap * sizeof *p);
            if (p == NULL)
                return gb_error_set(GB_ENOMEM, "out of memory");
            s->te = p;
            s->cap_e = cap;
        }
    }
    s->te[s->ne++] = t;
    return GB_OK;
}

/* every edge whose angle the samples so far settle (before the end: at most the
 * sample 3 before the last; at the end: up to th_end, as the whole walk) */
static int stream_edges(gb_pulse_stream *s)
{
    if (!s->started)
        return GB_OK;
    const double bound = s->ended ? s->th_end : s->got >= 3 ? s->y[s->got - 3 - s->off] : -INFINITY;
    for (;;) {
        if (s->m == s->np) {
            s->m = 0;
            s->rev += 1.0;
        }
        double ang = s->opt.phase + 2.0 * M_PI * s->rev + s->pattern[s->m];
        if (s->ended ? ang > bound : !(ang <= bound))
            return GB_OK;
        int rc = push_time(s, gb_theta_curve_invert(&s->curve, ang, &s->cursor) * s->fs);
        if (rc != GB_OK)
            return rc;
        s->m++;
    }
}

int gb_pulse_stream_push(gb_pulse_stream *s, const double *theta, size_t m)
{
    if (m > s->n_theta - s->got)
        return gb_error_set(GB_EINVAL, "%zu angle samples pushed past the %zu announced", m, s->n_theta);
    if (m == 0)
        return GB_OK;
    /* the window keeps what the walk, its slopes and th_end's piece still read */
    size_t keep = s->got;
    if (s->started) {
        keep = s->cursor >= 4 ? s->cursor - 4 : 0;
        size_t ke = s->i_end >= 3 ? s->i_end - 3 : 0;
        keep = keep < ke ? keep : ke;
    } else {
        keep = 0;   /* not started: every sample (the mean speed may be needed) */
    }
    if (keep > s->off) {
        memmove(s->y, s->y + (keep - s->off), (s->got - keep) * sizeof *s->y);
        s->off = keep;
    }
    if (s->got - s->off + m > s->cap_y) {
        size_t cap = 2 * (s->got - s->off + m) + 64;
        double *p = realloc(s->y, cap * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        s->y = p;
        s->cap_y = cap;
    }
    for (size_t k = 0; k < m; k++) {
        const size_t i = s->got + k;
        if (!isfinite(theta[k]))
            return gb_error_set(GB_EDATA, "angle is not finite at sample %zu", i);
        if (i > 0 && theta[k] < (k > 0 ? theta[k - 1] : s->last))
            return gb_error_set(GB_EDATA, "angle decreases at sample %zu (t = %.9g s): "
                                "the shaft must turn one way", i, (double)i / s->fs);
    }
    memcpy(s->y + (s->got - s->off), theta, m * sizeof *theta);
    s->got += m;
    s->last = theta[m - 1];
    s->curve.y = s->y;
    s->curve.off = s->off;
    if (s->got >= 3 && !isfinite(s->curve.y_first)) {
        s->curve.y_first = s->y[0];
        s->curve.slope0 = gb_theta_curve_slope(&s->curve, 0);
        if (s->curve.slope0 > 0.0)
            stream_start(s);
    }
    if (s->got == s->n_theta) {
        const size_t n = s->n_theta;
        s->curve.y_last = s->y[n - 1 - s->off];
        double span_t = (double)(n - 1) / s->fs;
        double mean = (s->curve.y_last - s->curve.y_first) / span_t;
        if (!(mean > 0.0))
            return gb_error_set(GB_EDATA, "angle does not advance over the record");
        s->curve.slope1 = gb_theta_curve_slope(&s->curve, n - 1);
        if (!(s->curve.slope1 > 0.0))
            s->curve.slope1 = mean;
        if (!s->started) {
            s->curve.slope0 = mean;   /* a shaft starting at rest */
            stream_start(s);
        }
        const double t_out_end = (double)(s->n - 1) / s->fs, ext = (SYNTH_HALF + 2.0) / s->fs;
        s->th_end = gb_theta_curve_eval(&s->curve, t_out_end + ext);
        s->ended = 1;
    }
    return stream_edges(s);
}

size_t gb_pulse_stream_read(gb_pulse_stream *s, double *out, size_t max)
{
    if (!s->started)
        return 0;
    size_t ready = s->ended ? s->n : s->got > STREAM_LAG ? s->got - STREAM_LAG : 0;
    if (ready > s->n)
        ready = s->n;
    if (ready <= s->emitted)
        return 0;
    const size_t k0 = s->emitted, k1 = ready - k0 < max ? ready : k0 + max;
    const double span = s->opt.high - s->opt.low;
    /* the ideal square wave */
    for (size_t k = k0; k < k1; k++) {
        while (s->e_base < s->q0 + s->ne && s->te[s->e_base - s->q0] <= (double)k) {
            s->level = !s->level;
            s->e_base++;
        }
        out[k - k0] = s->opt.low + span * s->level;
    }
    /* each edge's band-limited correction, in edge order */
    for (size_t j = 0; j < s->ne; j++) {
        const size_t q = s->q0 + j;
        const double te = s->te[j];
        double lo = ceil(te - SYNTH_HALF), hi = floor(te + SYNTH_HALF);
        if (lo < 0.0)
            lo = 0.0;
        if (hi > (double)(s->n - 1))
            hi = (double)(s->n - 1);
        if (lo < (double)k0)
            lo = (double)k0;
        if (hi > (double)(k1 - 1))
            hi = (double)(k1 - 1);
        if (lo > hi)
            continue;
        int rises = ((q % 2) == 0) == (s->first_level == 0);
        double sign = rises ? span : -span;
        for (double kk = lo; kk <= hi; kk += 1.0) {
            double tau = kk - te;
            out[(size_t)kk - k0] += sign * (step_eval(&s->st, tau) - (tau >= 0.0 ? 1.0 : 0.0));
        }
    }
    s->emitted = k1;
    return k1 - k0;
}
