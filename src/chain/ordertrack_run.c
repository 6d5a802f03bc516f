/* Order tracking over a recording (docs/ordertrack.md): the chain's tach and analysed
 * revolutions over any speed law, then per channel either computed order tracking on
 * the chain's anti-aliased angle-domain signal (gb_cot_track) or the Vold-Kalman filter
 * on the time samples with theta_k(t) = k (theta(t) - theta_start) from the tach's shaft
 * angle (gb_vold_kalman_*). Channels run in parallel (OpenMP), each the same bits as alone. */
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/ordertrack.h"

#include "common/big_alloc.h"
#include "dsp/tach_internal.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define OT_MAX_ORDERS 64
#define OT_BAND 0.45   /* of fs: what a recording holds below its anti-alias filter */

void gb_ordertrack_options_init(gb_ordertrack_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    gb_chain_options_init(&opt->chain);
    opt->chain.samples_per_rev = 0;
    gb_cot_options_init(&opt->cot);
    gb_vk_options_init(&opt->vk);
    opt->method = GB_ORDERTRACK_COT;
    opt->vk_points_hz = 100.0;
}

static void channel_free(gb_ordertrack_channel *c)
{
    free(c->name);
    free(c->unit);
    free(c->time_s);
    free(c->rpm);
    free(c->amplitude);
    free(c->phase);
    free(c->waveform);
    free(c->envelope);
}

void gb_ordertrack_result_destroy(gb_ordertrack_result *res)
{
    if (res == NULL)
        return;
    for (size_t i = 0; i < res->n_channels && res->channels != NULL; i++)
        channel_free(&res->channels[i]);
    free(res->channels);
    free(res->orders);
    free(res);
}

static char *dup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d != NULL)
        memcpy(d, s, n);
    return d;
}

/* ---- options and channels ------------------------------------------------------------ */
static int check_orders(const gb_ordertrack_options *opt)
{
    if (opt->chain.tach == NULL || opt->chain.tach[0] == '\0')
        return gb_error_set(GB_EINVAL, "ordertrack: no reference tach channel given (the orders are "
                            "multiples of its shaft's speed)");
    if (opt->orders == NULL || opt->n_orders == 0)
        return gb_error_set(GB_EINVAL, "ordertrack: no order given");
    if (opt->n_orders > OT_MAX_ORDERS)
        return gb_error_set(GB_EINVAL, "ordertrack: %zu orders (at most %d at once)", opt->n_orders, OT_MAX_ORDERS);
    for (size_t j = 0; j < opt->n_orders; j++) {
        if (!(opt->orders[j] > 0.0) || !isfinite(opt->orders[j]))
            return gb_error_set(GB_EINVAL, "ordertrack: order %g is not positive (orders are multiples of the "
                                "reference shaft's speed, > 0)", opt->orders[j]);
        for (size_t i = 0; i < j; i++)
            if (opt->orders[i] == opt->orders[j])
                return gb_error_set(GB_EINVAL, "ordertrack: order %g is given twice", opt->orders[j]);
    }
    if (opt->method != GB_ORDERTRACK_COT && opt->method != GB_ORDERTRACK_VK)
        return gb_error_set(GB_EINVAL, "ordertrack: unknown method %d", (int)opt->method);
    if (opt->method == GB_ORDERTRACK_VK && !(opt->vk_points_hz > 0.0 && isfinite(opt->vk_points_hz)))
        return gb_error_set(GB_EINVAL, "ordertrack: %g track points per second is not positive", opt->vk_points_hz);
    return GB_OK;
}

/* S: given, or the smallest power of two >= 64 and >= 4 k_max; orders below S/2 */
static int choose_spr(const gb_ordertrack_options *opt, size_t *S)
{
    double kmax = 0.0;
    for (size_t j = 0; j < opt->n_orders; j++)
        kmax = fmax(kmax, opt->orders[j]);
    size_t s = opt->chain.samples_per_rev;
    if (s == 0) {
        s = 64;
        while ((double)s < 4.0 * kmax && s < (1u << 24))
            s *= 2;
    }
    if (!(kmax < (double)(s / 2)))
        return gb_error_set(GB_EINVAL, "ordertrack: order %g is not below S/2 = %zu orders (%zu samples per "
                            "revolution: the angle domain holds no order above S/2; raise --samples-per-rev)",
                            kmax, s / 2, s);
    *S = s;
    return GB_OK;
}

/* the channels the run processes: the given ones (distinct), else every channel with no
 * ppr attribute but the tach (the chain's default) */
static int channel_list(const gb_recording *rec, const gb_chain_options *co, const char ***names, size_t *n)
{
    const size_t total = gb_recording_count(rec);
    const char **list = malloc((total + co->n_channels + 1) * sizeof *list);
    if (list == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t k = 0;
    if (co->channels != NULL) {
        for (size_t i = 0; i < co->n_channels; i++) {
            gb_channel ch;
            if (co->channels[i] == NULL || gb_recording_get(rec, co->channels[i], &ch) != GB_OK) {
                free(list);
                return co->channels[i] == NULL ? gb_error_set(GB_EINVAL, "ordertrack: NULL channel name")
                                               : gb_error_code();
            }
            for (size_t j = 0; j < k; j++)
                if (strcmp(list[j], co->channels[i]) == 0) {
                    free(list);
                    return gb_error_set(GB_EINVAL, "channel '%s' is listed twice", co->channels[i]);
                }
            list[k++] = co->channels[i];
        }
    } else {
        for (size_t i = 0; i < total; i++) {
            gb_channel ch;
            if (gb_recording_channel(rec, i, &ch) != GB_OK) {
                free(list);
                return gb_error_code();
            }
            if (ch.ppr == 0 && (co->tach == NULL || strcmp(ch.name, co->tach) != 0))
                list[k++] = ch.name;
        }
    }
    if (k == 0) {
        free(list);
        return gb_error_set(GB_EINVAL, "ordertrack: no channel to track (every channel is a tach)");
    }
    *names = list;
    *n = k;
    return GB_OK;
}

/* the orders within the recording's band at the fastest speed of the analysed revolutions */
static int check_band(const gb_ordertrack_options *opt, const char *name, double fs, double max_rpm)
{
    for (size_t j = 0; j < opt->n_orders; j++) {
        const double f = opt->orders[j] * max_rpm / 60.0;
        if (!(f < OT_BAND * fs))
            return gb_error_set(GB_EINVAL, "ordertrack: order %g reaches %.6g Hz at the fastest speed (%.6g rpm), "
                                "beyond the anti-alias limit 0.45 fs = %.6g Hz of channel '%s': the recording "
                                "does not hold it there", opt->orders[j], f, max_rpm, OT_BAND * fs, name);
    }
    return GB_OK;
}

static void summary_from(gb_ordertrack_result *res, const gb_chain_result *cr)
{
    res->revolutions = cr->revolutions;
    res->samples_per_rev = cr->samples_per_rev;
    res->theta_start = cr->theta_start;
    res->first_edge_s = cr->first_edge_s;
    res->last_edge_s = cr->last_edge_s;
    res->mean_rpm = cr->mean_rpm;
    res->min_rpm = cr->min_rpm;
    res->max_rpm = cr->max_rpm;
}

static gb_chain_options chain_for(const gb_ordertrack_options *opt, size_t S, const char *const *names,
                                  size_t n, int keep)
{
    gb_chain_options co = opt->chain;
    co.samples_per_rev = S;
    co.mesh_order = 1;
    co.channels = names;
    co.n_channels = n;
    co.keep_angle_signals = keep;
    co.drop_time_grid = !keep;
    co.max_speed_variation = INFINITY;
    return co;
}

/* ---- computed order tracking ---------------------------------------------------------- */
/* one channel: its own chain (the angle-domain signal kept), its windows */
static int cot_channel(const gb_recording *rec, const gb_ordertrack_options *opt, size_t S, const char *name,
                       gb_ordertrack_channel *out, gb_ordertrack_result *summary)
{
    const char *one[1] = { name };
    gb_chain_options co = chain_for(opt, S, one, 1, 1);
    gb_chain_result *cr = gb_chain_run(rec, &co);
    if (cr == NULL)
        return gb_error_code();
    gb_channel ch;
    int rc = gb_recording_get(rec, name, &ch);
    if (rc == GB_OK)
        rc = check_band(opt, name, ch.sample_rate, cr->max_rpm);
    size_t nw = 0;
    if (rc == GB_OK && (rc = gb_cot_window_count(cr->revolutions, &opt->cot, &nw)) == GB_OK && nw == 0)
        rc = gb_error_set(GB_EDATA, "ordertrack: %zu analysed revolutions do not hold one window of %zu "
                          "(give a shorter window)", cr->revolutions, opt->cot.window_revs);
    const size_t K = opt->n_orders;
    if (rc == GB_OK) {
        out->n_points = nw;
        out->time_s = malloc(nw * sizeof *out->time_s);
        out->rpm = malloc(nw * sizeof *out->rpm);
        out->amplitude = malloc(nw * K * sizeof *out->amplitude);
        out->phase = malloc(nw * K * sizeof *out->phase);
        if (out->time_s == NULL || out->rpm == NULL || out->amplitude == NULL || out->phase == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    if (rc == GB_OK)
        rc = gb_cot_track(cr->channels[0].angle, cr->revolutions, S, opt->orders, K, &opt->cot, out->amplitude,
                          out->phase);
    if (rc == GB_OK)
        rc = gb_cot_window_times(cr->t_query, cr->revolutions, S, &opt->cot, out->time_s, out->rpm);
    if (rc == GB_OK && summary != NULL)
        summary_from(summary, cr);
    gb_chain_result_destroy(cr);
    return rc;
}

/* ---- Vold-Kalman ------------------------------------------------------------------------ */
typedef struct vk_plan {
    double fs;
    size_t i0, n;              /* the span's samples of the channels it serves */
    gb_vold_kalman *vk;
    double *theta;             /* [n] theta(t_i) - theta_start, rad */
    double *phases;            /* [K n] k theta: the plan keeps pointers into it */
} vk_plan;

/* the samples of a channel at fs with n_ch samples whose times lie between the analysed
 * revolutions' first and last edge */
static void vk_span(const gb_chain_result *cr, double fs, size_t n_ch, size_t *i0, size_t *n)
{
    double a = ceil(cr->first_edge_s * fs), b = floor(cr->last_edge_s * fs);
    if (b > (double)n_ch - 1.0)
        b = (double)n_ch - 1.0;
    *i0 = a > 0.0 ? (size_t)a : 0;
    *n = b >= a ? (size_t)(b - a) + 1 : 0;
}

static int vk_plan_make(vk_plan *p, const gb_chain_result *cr, const gb_ordertrack_options *opt)
{
    const size_t K = opt->n_orders, n = p->n;
    p->theta = gb_big_alloc(n * sizeof *p->theta);
    double *th = gb_big_alloc(n * K * sizeof *th);
    double **rows = malloc(K * sizeof *rows);
    if (p->theta == NULL || th == NULL || rows == NULL) {
        free(th);
        free(rows);
        return gb_error_set(GB_ENOMEM, "ordertrack: out of memory (the phases of %zu samples)", n);
    }
    const gb_shaft_angle *sa = gb_tach_shaft_angle(cr->tach);
    gb_shaft_angle_walk w = { 0 };
    for (size_t i = 0; i < n; i++)
        p->theta[i] = gb_shaft_angle_at_walk(sa, (double)(p->i0 + i) / p->fs, &w) - cr->theta_start;
    for (size_t k = 0; k < K; k++) {
        rows[k] = th + k * n;
        for (size_t i = 0; i < n; i++)
            rows[k][i] = opt->orders[k] * p->theta[i];
    }
    p->vk = gb_vold_kalman_create((const double *const *)rows, K, n, p->fs, &opt->vk);
    p->phases = th;   /* kept by the plan (not copied) until it is destroyed */
    free(rows);
    return p->vk != NULL ? GB_OK : gb_error_code();
}

static int vk_channel(const gb_recording *rec, const gb_ordertrack_options *opt, const vk_plan *p,
                      const gb_chain_result *cr, const char *name, gb_ordertrack_channel *out)
{
    gb_channel ch;
    int rc = gb_recording_get(rec, name, &ch);
    if (rc != GB_OK)
        return rc;
    const size_t K = opt->n_orders, n = p->n;
    size_t step = (size_t)llround(p->fs / opt->vk_points_hz);
    if (step < 1)
        step = 1;
    const size_t np = (n + step - 1) / step;
    double *amp = gb_big_alloc(n * K * sizeof *amp), *ph = gb_big_alloc(n * K * sizeof *ph);
    double *wave = opt->keep_waveforms ? gb_big_alloc(n * K * sizeof *wave) : NULL;
    double *ra[OT_MAX_ORDERS], *rp[OT_MAX_ORDERS], *rw[OT_MAX_ORDERS];
    out->n_points = np;
    out->time_s = malloc(np * sizeof *out->time_s);
    out->rpm = malloc(np * sizeof *out->rpm);
    out->amplitude = malloc(np * K * sizeof *out->amplitude);
    out->phase = malloc(np * K * sizeof *out->phase);
    if (amp == NULL || ph == NULL || (opt->keep_waveforms && wave == NULL) || out->time_s == NULL ||
        out->rpm == NULL || out->amplitude == NULL || out->phase == NULL) {
        free(amp);
        free(ph);
        free(wave);
        return gb_error_set(GB_ENOMEM, "ordertrack: out of memory (channel '%s')", name);
    }
    for (size_t k = 0; k < K; k++) {
        ra[k] = amp + k * n;
        rp[k] = ph + k * n;
        rw[k] = wave != NULL ? wave + k * n : NULL;
    }
    rc = gb_vold_kalman_execute(p->vk, ch.data + p->i0, NULL, ra, rp, wave != NULL ? rw : NULL);
    if (rc != GB_OK) {
        gb_error_prefix("channel '%s': ", name);
        free(amp);
        free(ph);
        free(wave);
        return rc;
    }
    const gb_shaft_angle *sa = gb_tach_shaft_angle(cr->tach);
    for (size_t q = 0; q < np; q++) {
        const size_t i = q * step;
        const double t = (double)(p->i0 + i) / p->fs;
        out->time_s[q] = t;
        out->rpm[q] = gb_shaft_angle_speed(sa, t) * 60.0 / (2.0 * M_PI);
        for (size_t k = 0; k < K; k++) {
            out->amplitude[q * K + k] = ra[k][i];
            out->phase[q * K + k] = rp[k][i];
        }
    }
    if (opt->keep_waveforms) {
        out->n_samples = n;
        out->first_sample = p->i0;
        out->sample_rate = p->fs;
        out->waveform = wave;
        out->envelope = amp;   /* the amplitude rows: the same order-major layout */
    } else {
        free(amp);
    }
    free(ph);
    return GB_OK;
}

/* ---- the run ---------------------------------------------------------------------------- */
typedef struct ot_run {
    const gb_recording *rec;
    const gb_ordertrack_options *opt;
    size_t S, n_names;
    const char **names;
    gb_ordertrack_result *res;
    int *rc;                   /* [n_names] */
    char (*msg)[512];          /* [n_names] each channel's error message */
    gb_chain_result *probe;    /* VK: the tach and the revolutions */
    vk_plan *plans;            /* VK: [n_plans] */
    size_t n_plans;
    size_t *plan_of;           /* VK: [n_names] */
} ot_run;

static int threads_of(const gb_ordertrack_options *opt)
{
    return opt->threads > 0 ? opt->threads : omp_get_max_threads();
}

/* the first failing channel's error, in channel order (the same whatever the threads) */
static int first_error(ot_run *r)
{
    for (size_t i = 0; i < r->n_names; i++)
        if (r->rc[i] != GB_OK)
            return gb_error_set(r->rc[i], "%s", r->msg[i]);
    return GB_OK;
}

static void keep_error(ot_run *r, size_t i, int rc)
{
    r->rc[i] = rc;
    if (rc != GB_OK)
        snprintf(r->msg[i], sizeof r->msg[i], "%s", gb_error_message());
}

static int run_cot(ot_run *r)
{
    const long n = (long)r->n_names;
#pragma omp parallel for num_threads(threads_of(r->opt)) schedule(dynamic, 1)
    for (long i = 0; i < n; i++)
        keep_error(r, (size_t)i, cot_channel(r->rec, r->opt, r->S, r->names[i], &r->res->channels[i],
                                             i == 0 ? r->res : NULL));
    return first_error(r);
}

static int run_vk(ot_run *r)
{
    /* the tach and the analysed revolutions, from the first channel's chain */
    gb_chain_options co = chain_for(r->opt, r->S, r->names, 1, 0);
    r->probe = gb_chain_run(r->rec, &co);
    if (r->probe == NULL)
        return gb_error_code();
    summary_from(r->res, r->probe);
    r->plans = calloc(r->n_names, sizeof *r->plans);
    r->plan_of = calloc(r->n_names, sizeof *r->plan_of);
    if (r->plans == NULL || r->plan_of == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    /* one plan per rate and span */
    for (size_t i = 0; i < r->n_names; i++) {
        gb_channel ch;
        int rc = gb_recording_get(r->rec, r->names[i], &ch);
        if (rc == GB_OK)
            rc = check_band(r->opt, r->names[i], ch.sample_rate, r->probe->max_rpm);
        if (rc != GB_OK)
            return rc;
        size_t i0, m;
        vk_span(r->probe, ch.sample_rate, ch.length, &i0, &m);
        size_t j = 0;
        while (j < r->n_plans && !(r->plans[j].fs == ch.sample_rate && r->plans[j].i0 == i0 && r->plans[j].n == m))
            j++;
        if (j == r->n_plans) {
            r->plans[j] = (vk_plan){ .fs = ch.sample_rate, .i0 = i0, .n = m };
            r->n_plans++;
            if ((rc = vk_plan_make(&r->plans[j], r->probe, r->opt)) != GB_OK) {
                gb_error_prefix("channel '%s': ", r->names[i]);
                return rc;
            }
        }
        r->plan_of[i] = j;
    }
    const long n = (long)r->n_names;
#pragma omp parallel for num_threads(threads_of(r->opt)) schedule(dynamic, 1)
    for (long i = 0; i < n; i++)
        keep_error(r, (size_t)i, vk_channel(r->rec, r->opt, &r->plans[r->plan_of[i]], r->probe, r->names[i],
                                            &r->res->channels[i]));
    return first_error(r);
}

gb_ordertrack_result *gb_ordertrack_run(const gb_recording *rec, const gb_ordertrack_options *opt)
{
    if (rec == NULL || opt == NULL) {
        gb_error_set(GB_EINVAL, "ordertrack: NULL recording or options");
        return NULL;
    }
    ot_run r = { .rec = rec, .opt = opt };
    int rc = check_orders(opt);
    if (rc == GB_OK)
        rc = choose_spr(opt, &r.S);
    if (rc == GB_OK)
        rc = channel_list(rec, &opt->chain, &r.names, &r.n_names);
    if (rc == GB_OK) {
        r.res = calloc(1, sizeof *r.res);
        r.rc = calloc(r.n_names, sizeof *r.rc);
        r.msg = calloc(r.n_names, sizeof *r.msg);
        if (r.res == NULL || r.rc == NULL || r.msg == NULL ||
            (r.res->channels = calloc(r.n_names, sizeof *r.res->channels)) == NULL ||
            (r.res->orders = malloc(opt->n_orders * sizeof *r.res->orders)) == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
    }
    if (rc == GB_OK) {
        r.res->method = opt->method;
        r.res->n_orders = opt->n_orders;
        memcpy(r.res->orders, opt->orders, opt->n_orders * sizeof *opt->orders);
        r.res->n_channels = r.n_names;
        for (size_t i = 0; i < r.n_names && rc == GB_OK; i++) {
            gb_channel ch;
            gb_recording_get(rec, r.names[i], &ch);
            r.res->channels[i].name = dup(ch.name);
            r.res->channels[i].unit = dup(ch.unit != NULL ? ch.unit : "");
            if (r.res->channels[i].name == NULL || r.res->channels[i].unit == NULL)
                rc = gb_error_set(GB_ENOMEM, "out of memory");
        }
    }
    if (rc == GB_OK)
        rc = opt->method == GB_ORDERTRACK_COT ? run_cot(&r) : run_vk(&r);
    for (size_t j = 0; j < r.n_plans; j++) {
        gb_vold_kalman_destroy(r.plans[j].vk);
        free(r.plans[j].theta);
        free(r.plans[j].phases);
    }
    free(r.plans);
    free(r.plan_of);
    gb_chain_result_destroy(r.probe);
    free(r.names);
    free(r.rc);
    free(r.msg);
    if (rc != GB_OK) {
        gb_ordertrack_result_destroy(r.res);
        return NULL;
    }
    return r.res;
}
