/* Check 3: the run-up tests of a campaign (docs/validate.md "Check 3"). The bench
 * recording's order cuts of the mesh order and its multiples (computed order tracking,
 * gb_ordertrack_run) against the model's, simulated over the same speed law: the
 * campaign's speed_profile, or the straight ramp fitted to the bench's worm tach. Both
 * cuts on a common speed grid, each divided by its median (units differ), then the
 * shape correlation over speed and the resonance peaks' speeds and heights. */
#include "gearbench/validate.h"
#include "gearbench/bench.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/ordermap_run.h"
#include "validate_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* a run-up's worm speed must span at least this fraction of its mean (max - min) over
 * the analysed revolutions: the steady chain's own limit (gb_chain_options) */
#define RUNUP_MIN_SPAN 0.10
/* the fitted ramp: rms of the window speeds about the line at most this fraction of
 * the speed span, else the law is not a ramp and must be given */
#define RUNUP_RAMP_RMS 0.03
/* a resonance peak: an interior local maximum at least this many times the higher of
 * its two bases (the lowest point between it and the next higher point, or the grid's
 * end, on either side), at least RUNUP_EDGE of the grid from either end */
#define RUNUP_PEAK_PROMINENCE 1.5
#define RUNUP_EDGE 0.05

/* a cut is flat when its (max - min) over its median, on the points used, is below this
 * on both sides: their correlation is then that of the windows' scatter, reported but
 * not judged (the TE below its resonances: quasi-static, the same at every speed) */
#define RUNUP_FLAT 0.25
/* common grid points: one per bench window, within these */
#define RUNUP_GRID_MIN 32
#define RUNUP_GRID_MAX 400

/* monotonic wall clock, s (validate.c's own: its caller, so not called from here) */
static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void cut_free(gb_runup_cut *c)
{
    free(c->exp);
    free(c->num);
    free(c->excluded);
}

static void runup_free(gb_runup_result *r)
{
    for (size_t i = 0; i < r->n_cuts; i++)
        cut_free(&r->cuts[i]);
    free(r->cuts);
    free(r->rpm);
    gb_ordermap_result_destroy(r->exp_map);
    gb_ordermap_result_destroy(r->num_map);
    gb_ordermap_result_destroy(r->campbell_map);
    gb_campbell_destroy(r->campbell);
    memset(r, 0, sizeof *r);
}

void gb_validate_runups_free(gb_validation *v)
{
    for (size_t i = 0; i < v->n_runups; i++)
        runup_free(&v->runups[i]);
    free(v->runups);
    v->runups = NULL;
    v->n_runups = 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_of(const double *x, size_t n, double *scratch)
{
    memcpy(scratch, x, n * sizeof *x);
    qsort(scratch, n, sizeof *scratch, cmp_double);
    return n % 2 ? scratch[n / 2] : 0.5 * (scratch[n / 2 - 1] + scratch[n / 2]);
}

/* Pearson correlation of x and y over n points; NAN when either is constant */
static double pearson(const double *x, const double *y, size_t n)
{
    double mx = 0.0, my = 0.0;
    for (size_t i = 0; i < n; i++) {
        mx += x[i];
        my += y[i];
    }
    mx /= (double)n;
    my /= (double)n;
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    for (size_t i = 0; i < n; i++) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
        syy += (y[i] - my) * (y[i] - my);
    }
    return sxx > 0.0 && syy > 0.0 ? sxy / sqrt(sxx * syy) : NAN;
}

/* One channel's order j over speed, from its tracking windows (sorted by speed),
 * read on the grid by linear interpolation. */
typedef struct track_point {
    double rpm, a;
} track_point;

static int cmp_point(const void *a, const void *b)
{
    return cmp_double(&((const track_point *)a)->rpm, &((const track_point *)b)->rpm);
}

static int cut_on_grid(const gb_ordertrack_channel *ch, size_t n_orders, size_t j, const double *grid,
                       size_t n_grid, double *out)
{
    const size_t n = ch->n_points;
    track_point *pt = malloc(n * sizeof *pt);
    if (pt == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        pt[i] = (track_point){ ch->rpm[i], ch->amplitude[i * n_orders + j] };
    qsort(pt, n, sizeof *pt, cmp_point);
    size_t k = 0;
    for (size_t g = 0; g < n_grid; g++) {
        double x = grid[g];
        while (k + 2 < n && pt[k + 1].rpm < x)
            k++;
        double x0 = pt[k].rpm, x1 = pt[k + 1].rpm;
        double f = x1 > x0 ? (x - x0) / (x1 - x0) : 0.0;
        f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
        out[g] = pt[k].a + f * (pt[k + 1].a - pt[k].a);
    }
    free(pt);
    return GB_OK;
}

#define MAX_PEAKS 8

/* The resonance peaks of a[n] over the ascending speeds rpm[n] (docs/validate.md "Check
 * 3"): interior local maxima at least RUNUP_PEAK_PROMINENCE times their higher base (the
 * lowest point between the peak and the next higher point, or the end, on each side),
 * at least RUNUP_EDGE of the points from either end; each speed refined by the parabola
 * through its three points. The most prominent first; returns how many (<= MAX_PEAKS). */
static size_t find_peaks(const double *rpm, const double *a, size_t n, double *peak_rpm,
                         double *peak_a)
{
    size_t edge = (size_t)ceil(RUNUP_EDGE * (double)n);
    if (edge < 1)
        edge = 1;
    size_t count = 0;
    double prom_of[MAX_PEAKS];
    for (size_t i = edge; i + edge < n; i++) {
        if (!(a[i] > a[i - 1] && a[i] >= a[i + 1]))
            continue;
        double left = a[i], right = a[i];
        for (size_t k = i; k-- > 0;) {
            if (a[k] > a[i])
                break;
            left = fmin(left, a[k]);
        }
        for (size_t k = i + 1; k < n; k++) {
            if (a[k] > a[i])
                break;
            right = fmin(right, a[k]);
        }
        double base = fmax(left, right);
        double prom = base > 0.0 ? a[i] / base : INFINITY;
        if (!(prom >= RUNUP_PEAK_PROMINENCE))
            continue;
        /* the parabola through the three points, in the speed of each */
        double x0 = rpm[i - 1], x1 = rpm[i], x2 = rpm[i + 1];
        double y0 = a[i - 1], y1 = a[i], y2 = a[i + 1];
        double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1), c2 = (d12 - d01) / (x2 - x0);
        double xp = x1, yp = y1;
        if (c2 < 0.0) {
            double c1 = d01 - c2 * (x0 + x1);   /* y = y0 + ... : slope form */
            xp = -c1 / (2.0 * c2);
            xp = xp < x0 ? x0 : (xp > x2 ? x2 : xp);
            yp = y0 + d01 * (xp - x0) + c2 * (xp - x0) * (xp - x1);
        }
        /* keep the MAX_PEAKS most prominent, sorted */
        size_t at = count;
        while (at > 0 && prom_of[at - 1] < prom)
            at--;
        if (at >= MAX_PEAKS)
            continue;
        size_t last = count < MAX_PEAKS ? count : MAX_PEAKS - 1;
        for (size_t k = last; k > at; k--) {
            prom_of[k] = prom_of[k - 1];
            peak_rpm[k] = peak_rpm[k - 1];
            peak_a[k] = peak_a[k - 1];
        }
        prom_of[at] = prom;
        peak_rpm[at] = xp;
        peak_a[at] = yp;
        if (count < MAX_PEAKS)
            count++;
    }
    return count;
}

/* The metrics and verdicts of one cut (exp and num filled on the grid, excluded set):
 * over the points not excluded, the medians, the correlation, and the resonance peaks:
 * the model's most prominent peak, matched to the bench's peak nearest in speed. A peak
 * on the bench alone is named in the note but does not fail (a component at a fixed
 * frequency crossing the order looks the same); a model peak the bench lacks fails. */
static void judge_cut(const gb_tolerances *tol, const double *grid, size_t n, gb_runup_cut *c,
                      double *scratch)
{
    double *g = scratch + n, *e = scratch + 2 * n, *m = scratch + 3 * n;
    size_t u = 0;
    for (size_t i = 0; i < n; i++) {
        if (c->excluded[i])
            continue;
        g[u] = grid[i];
        e[u] = c->exp[i];
        m[u] = c->num[i];
        u++;
    }
    c->n_used = u;
    c->peak_speed_difference = c->peak_ratio = NAN;
    c->exp_peak_rpm = c->num_peak_rpm = c->exp_peak_ratio = c->num_peak_ratio = NAN;
    c->peak_speed_pass = c->peak_ratio_pass = -1;
    if (u < 8) {
        c->exp_median = c->num_median = c->correlation = NAN;
        c->correlation_pass = gb_validate_judge_min(NAN, tol->runup_correlation_min);
        snprintf(c->peak_note, sizeof c->peak_note, "%zu speeds left of %zu (the rest near a line "
                 "frequency): not compared", u, n);
        return;
    }
    c->exp_median = median_of(e, u, scratch);
    c->num_median = median_of(m, u, scratch);
    c->correlation = pearson(e, m, u);
    c->correlation_pass = gb_validate_judge_min(c->correlation, tol->runup_correlation_min);
    double spread[2];
    for (int side = 0; side < 2; side++) {
        const double *x = side ? m : e;
        double lo = INFINITY, hi = -INFINITY;
        for (size_t i = 0; i < u; i++) {
            lo = fmin(lo, x[i]);
            hi = fmax(hi, x[i]);
        }
        spread[side] = (hi - lo) / (side ? c->num_median : c->exp_median);
    }
    char flat[96] = "";
    if (spread[0] < RUNUP_FLAT && spread[1] < RUNUP_FLAT) {
        c->correlation_pass = -1;
        snprintf(flat, sizeof flat, "; flat over speed (spread %.1f %% bench, %.1f %% model): "
                 "the correlation is not judged", 100.0 * spread[0], 100.0 * spread[1]);
    }
    double pe[MAX_PEAKS], ae[MAX_PEAKS], pn[MAX_PEAKS], an[MAX_PEAKS];
    size_t ne = find_peaks(g, e, u, pe, ae), nn = find_peaks(g, m, u, pn, an);
    c->n_exp_peaks = ne;
    c->num_peak = nn > 0;
    char others[96] = "";
    if (nn == 0) {
        c->exp_peak = 0;
        if (ne > 0)
            snprintf(others, sizeof others, " (the bench alone peaks at %.0f rpm, %.3g times its "
                     "median)", pe[0], ae[0] / c->exp_median);
        snprintf(c->peak_note, sizeof c->peak_note, "no resonance in range%s%s", others, flat);
        return;
    }
    c->num_peak_rpm = pn[0];
    c->num_peak_ratio = an[0] / c->num_median;
    if (ne == 0) {
        c->exp_peak = 0;
        snprintf(c->peak_note, sizeof c->peak_note, "the model has a resonance at %.0f rpm (%.3g "
                 "times its median), the bench none in range%s", pn[0], c->num_peak_ratio, flat);
        c->peak_speed_pass = isnan(tol->runup_peak_speed_max) ? -1 : 0;
        c->peak_ratio_pass = isnan(tol->runup_peak_ratio_max) ? -1 : 0;
        return;
    }
    size_t best = 0;
    for (size_t k = 1; k < ne; k++)
        if (fabs(pe[k] - pn[0]) < fabs(pe[best] - pn[0]))
            best = k;
    c->exp_peak = 1;
    c->exp_peak_rpm = pe[best];
    c->exp_peak_ratio = ae[best] / c->exp_median;
    c->peak_speed_difference = fabs(pe[best] / pn[0] - 1.0);
    double r = c->exp_peak_ratio / c->num_peak_ratio;
    c->peak_ratio = r >= 1.0 ? r : 1.0 / r;
    c->peak_speed_pass = gb_validate_judge_max(c->peak_speed_difference, tol->runup_peak_speed_max);
    c->peak_ratio_pass = gb_validate_judge_max(c->peak_ratio, tol->runup_peak_ratio_max);
    if (ne > 1)
        snprintf(others, sizeof others, "; %zu more bench peak%s", ne - 1, ne > 2 ? "s" : "");
    snprintf(c->peak_note, sizeof c->peak_note, "bench %.0f rpm, model %.0f rpm%s%s", pe[best], pn[0],
             others, flat);
}

/* The grid points of order `order` whose frequency lies within three bins of a
 * W-revolution window (3 rpm / (60 W) Hz: the Hann main lobe's two, and one for the
 * speed's change within the window) of a multiple of line_hz. */
static void exclude_lines(const double *grid, size_t n, double order, double line_hz, size_t W,
                          unsigned char *excluded)
{
    for (size_t i = 0; i < n; i++) {
        double f = order * grid[i] / 60.0, lobe = 3.0 * grid[i] / (60.0 * (double)W);
        excluded[i] = (unsigned char)gb_validate_on_line(f, lobe, line_hz);   /* check 1's rule */
    }
}

/* tach options of the bench's worm tach, as the steady chain sets them up */
static void bench_tach(const gb_validation *v, int ppr, gb_tach_options *o)
{
    const gb_campaign *c = v->campaign;
    gb_tach_options_init(o, ppr);
    o->policy = c->pulses;
    o->tolerance = c->tolerance;
    o->edges.threshold = c->threshold;
    o->edges.hysteresis = c->hysteresis;
    o->edges.polarity = c->falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
    if (v->tape_angles != NULL && v->tape_ppr == ppr)
        o->tape_angles = v->tape_angles;
}

static gb_ordertrack_result *track(const gb_recording *rec, const char *tach,
                                   const gb_tach_options *to, const char *const *names, size_t n,
                                   const double *orders, size_t n_orders, double from_s, double to_s,
                                   int jobs)
{
    gb_ordertrack_options o;
    gb_ordertrack_options_init(&o);
    o.chain.tach = tach;
    o.chain.tach_opt = *to;
    o.chain.channels = names;
    o.chain.n_channels = n;
    o.chain.from_s = from_s;
    o.chain.to_s = to_s;
    o.chain.jobs = 1;
    o.orders = orders;
    o.n_orders = n_orders;
    o.threads = jobs;
    return gb_ordertrack_run(rec, &o);
}

static gb_ordermap_result *map_of(const gb_recording *rec, const char *tach, const gb_tach_options *to,
                                  const char *channel, double orders_max, double from_s, double to_s,
                                  int jobs, int frequency)
{
    gb_ordermap_run_options o;
    gb_ordermap_run_options_init(&o);
    o.frequency = frequency;   /* the rpm-frequency map: its defaults, as `campbell --recording` */
    o.chain.tach = tach;
    o.chain.tach_opt = *to;
    o.chain.channels = &channel;
    o.chain.n_channels = 1;
    o.chain.from_s = from_s;
    o.chain.to_s = to_s;
    o.chain.jobs = 1;
    if (orders_max > 0.0)
        o.orders_max = orders_max;
    o.threads = jobs;
    return gb_ordermap_run(rec, &o);
}

/* The ramp through the bench's window speeds (least squares over time), as the law
 * "ramp:V0:V1:T" from the recording's first sample to its end. */
static int fit_ramp(const gb_campaign *c, const gb_campaign_test *t, const gb_ordertrack_channel *ch,
                    double duration, gb_runup_result *r)
{
    const size_t n = ch->n_points;
    double mt = 0.0, mv = 0.0, stt = 0.0, stv = 0.0;
    for (size_t i = 0; i < n; i++) {
        mt += ch->time_s[i];
        mv += ch->rpm[i];
    }
    mt /= (double)n;
    mv /= (double)n;
    for (size_t i = 0; i < n; i++) {
        stt += (ch->time_s[i] - mt) * (ch->time_s[i] - mt);
        stv += (ch->time_s[i] - mt) * (ch->rpm[i] - mv);
    }
    double b = stt > 0.0 ? stv / stt : 0.0, a = mv - b * mt, ss = 0.0;
    for (size_t i = 0; i < n; i++) {
        double e = ch->rpm[i] - (a + b * ch->time_s[i]);
        ss += e * e;
    }
    r->law_rms_rpm = sqrt(ss / (double)n);
    double span = r->exp_max_rpm - r->exp_min_rpm;
    if (r->law_rms_rpm > RUNUP_RAMP_RMS * span)
        return gb_error_set(GB_EDATA, "%s:%d: run-up test '%s': the worm tach's speed is not a "
                            "straight ramp (%.3g rpm rms about the best line, more than %g %% of its "
                            "%.4g rpm span): give the test a speed_profile (a CSV law of the run-up)",
                            c->path, t->line, t->name, r->law_rms_rpm, 100.0 * RUNUP_RAMP_RMS, span);
    double v0 = a, v1 = a + b * duration;
    if (!(v0 > 0.0 && v1 > 0.0 && v0 <= 30000.0 && v1 <= 30000.0))
        return gb_error_set(GB_EDATA, "%s:%d: run-up test '%s': the ramp fitted to the worm tach "
                            "runs from %.4g to %.4g rpm, outside (0, 30000] rpm: give a speed_profile",
                            c->path, t->line, t->name, v0, v1);
    snprintf(r->speed_law, sizeof r->speed_law, "ramp:%.10g:%.10g:%.10g", v0, v1, duration);
    r->law_from_tach = 1;
    return GB_OK;
}

/* The TE's order cuts (docs/validate.md "Check 3"): both tachs from their pulses, the TE of
 * gb_te_run on the worm's angle grid (S = TE_S per revolution, no averaging), then the
 * same computed order tracking as the channels (gb_cot_track over its windows, each at
 * the speed of the revolution centred on it). Filled like one ordertrack channel:
 * n_points, rpm, amplitude [n_points * n_orders] (owned by the caller). */
#define TE_S 256
static int te_track(const gb_validation *v, const gb_channel *tw, const gb_channel *tg,
                    const gb_tach_options *wo, const gb_tach_options *go, const double *orders,
                    size_t no, double from_s, double to_s, gb_ordertrack_channel *out)
{
    memset(out, 0, sizeof *out);
    gb_tach *wt = gb_tach_from_pulses(tw->data, tw->length, tw->sample_rate, wo);
    gb_tach *gt = wt != NULL ? gb_tach_from_pulses(tg->data, tg->length, tg->sample_rate, go) : NULL;
    gb_te_result *te = NULL;
    int rc = GB_OK;
    if (wt == NULL || gt == NULL) {
        rc = gb_error_prefix("tach channel '%s': ", wt == NULL ? tw->name : tg->name);
        goto done;
    }
    gb_te_options to;
    gb_te_options_init(&to);
    to.geom = v->te_geometry;
    to.samples_per_rev = TE_S;
    to.from_s = from_s;
    to.to_s = to_s;
    to.max_ratio_error = INFINITY;
    to.worm_name = tw->name;
    to.gear_name = tg->name;
    to.worm_tape = wo->tape_angles != NULL ? GB_TE_TAPE_CALIBRATED : GB_TE_TAPE_UNCORRECTED;
    to.gear_tape = go->tape_angles != NULL ? GB_TE_TAPE_CALIBRATED : GB_TE_TAPE_UNCORRECTED;
    if ((te = gb_te_run(wt, gt, &to)) == NULL) {
        rc = gb_error_prefix("transmission error: ");
        goto done;
    }
    gb_cot_options co;
    gb_cot_options_init(&co);
    size_t nw = 0;
    if ((rc = gb_cot_window_count(te->revolutions, &co, &nw)) != GB_OK)
        goto done;
    if (nw < 4) {
        rc = gb_error_set(GB_EDATA, "transmission error: %zu order-tracking windows, at least 4 "
                          "needed", nw);
        goto done;
    }
    out->n_points = nw;
    out->rpm = malloc(nw * sizeof *out->rpm);
    out->amplitude = malloc(nw * no * sizeof *out->amplitude);
    if (out->rpm == NULL || out->amplitude == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    if ((rc = gb_cot_track(te->te, te->revolutions, TE_S, orders, no, &co, out->amplitude, NULL)) == GB_OK)
        rc = gb_cot_window_times(te->t_query, te->revolutions, TE_S, &co, NULL, out->rpm);
done:
    if (rc != GB_OK) {
        free(out->rpm);
        free(out->amplitude);
        memset(out, 0, sizeof *out);
    }
    gb_te_result_destroy(te);
    gb_tach_destroy(wt);
    gb_tach_destroy(gt);
    return rc;
}

/* The Campbell diagram of the run-up (docs/validate.md "Check 3"): the rpm-frequency map of
 * the maps' bench channel (as `campbell --recording` computes it: gb_ordermap_run with its
 * defaults) and the modes of the model the test simulated (p: the campaign's parameters
 * and overrides, the test's torque and speed law) over that map's speed range, with the
 * mesh order lines h Z_w, h = 1..max(3, the largest whole runup_orders multiple), the
 * fractional multiples as orders asked, and the worm shaft's order 1 when Z_w > 1. */
#define CAMPBELL_SPEEDS 201
static int campbell_of(const gb_validation *v, const gb_campaign_test *t, const gb_recording *bench,
                       const gb_tach_options *bto, const gb_params *p, int jobs, gb_runup_result *r)
{
    const gb_campaign *c = v->campaign;
    const char *channel = c->pairs[r->map_pair].bench;
    r->campbell_map = map_of(bench, c->tach_worm, bto, channel, 0.0, t->from_s, t->to_s, jobs, 1);
    if (r->campbell_map == NULL)
        return gb_error_prefix("run-up test '%s': rpm-frequency map of '%s': ", t->name, channel);
    const gb_ordermap_result *fm = r->campbell_map;
    if (fm->n_rpm < 2 || !(fm->rpm[fm->n_rpm - 1] > fm->rpm[0]))
        return gb_error_set(GB_EDATA, "run-up test '%s': the rpm-frequency map of '%s' has %zu speed "
                            "bin%s (%.6g to %.6g rpm): the Campbell diagram needs two or more (a longer "
                            "run-up)", t->name, channel, fm->n_rpm, fm->n_rpm == 1 ? "" : "s",
                            fm->min_rpm, fm->max_rpm);
    if (fm->rpm[fm->n_rpm - 1] > 30000.0)
        return gb_error_set(GB_EDATA, "run-up test '%s': the bench reaches %.6g rpm, above the Campbell "
                            "diagram's 30000 rpm", t->name, fm->rpm[fm->n_rpm - 1]);
    double asked[10];
    size_t n_asked = 0;
    int harmonics = 3;
    for (size_t j = 0; j < c->n_runup_orders; j++) {
        double mlt = c->runup_orders[j];
        if (mlt == floor(mlt) && mlt >= 1.0 && mlt <= 64.0)
            harmonics = mlt > harmonics ? (int)mlt : harmonics;
        else if (n_asked < 8)
            asked[n_asked++] = mlt * (double)v->mesh_order;
    }
    if (v->mesh_order > 1)
        asked[n_asked++] = 1.0;
    gb_model *m = gb_model_create(p);
    if (m == NULL)
        return gb_error_prefix("run-up test '%s': the model for the Campbell diagram: ", t->name);
    const gb_campbell_options co = { .rpm_min = fm->rpm[0], .rpm_max = fm->rpm[fm->n_rpm - 1],
                                     .n_speeds = CAMPBELL_SPEEDS, .orders = asked, .n_orders = n_asked,
                                     .harmonics = harmonics };
    int rc = gb_campbell_compute(m, &co, &r->campbell);
    gb_model_destroy(m);
    if (rc != GB_OK)
        gb_error_prefix("run-up test '%s': Campbell diagram: ", t->name);
    return rc;
}

static int runup_one(const gb_validation *v, size_t index, int jobs, gb_runup_result *r)
{
    const gb_campaign *c = v->campaign;
    const gb_campaign_test *t = &c->runups[index];
    const size_t np = c->n_pairs, no = c->n_runup_orders;
    double t0 = now_s();
    memset(r, 0, sizeof *r);
    r->test = t;
    double orders[8];
    for (size_t j = 0; j < no; j++)
        orders[j] = c->runup_orders[j] * (double)v->mesh_order;
    const char **bench_names = malloc((np + 1) * sizeof *bench_names);
    const char **model_names = malloc((np + 1) * sizeof *model_names);
    gb_recording *bench = NULL, *sim = NULL;
    gb_ordertrack_result *te = NULL, *tn = NULL;
    gb_recording *bench_gear = NULL;
    gb_ordertrack_channel te_exp = { 0 }, te_num = { 0 };
    int has_te = 0;
    double *scratch = NULL;
    int rc = GB_OK;
    if (bench_names == NULL || model_names == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    bench_names[0] = c->tach_worm;
    for (size_t k = 0; k < np; k++) {
        bench_names[1 + k] = c->pairs[k].bench;
        model_names[k] = c->pairs[k].model;
    }
    gb_read_options ro = { .format = GB_FORMAT_AUTO, .channels = bench_names, .n_channels = np + 1 };
    bench = gb_recording_read(t->recording, &ro);
    if (bench == NULL) {
        /* a channel the campaign names that the recording lacks is the campaign's error */
        if (gb_error_code() == GB_ENOTFOUND) {
            char msg[768];
            snprintf(msg, sizeof msg, "%s", gb_error_message());
            rc = gb_error_set(GB_ECONFIG, "%s:%d: run-up test '%s': %s (tach_worm and the bench "
                              "channels of [pairs])", c->path, t->recording_line, t->name, msg);
        } else {
            rc = gb_error_prefix("%s:%d: run-up test '%s': ", c->path, t->recording_line, t->name);
        }
        goto done;
    }
    gb_channel tw;
    if ((rc = gb_recording_get(bench, c->tach_worm, &tw)) != GB_OK)
        goto done;
    int ppr = c->worm_ppr > 0 ? c->worm_ppr : tw.ppr > 0 ? tw.ppr : c->params.worm_ppr;
    r->duration_s = (double)tw.length / tw.sample_rate;

    /* the bench: its worm tach (calibrated tape when there is one) and the cuts */
    gb_tach_options bto;
    bench_tach(v, ppr, &bto);
    te = track(bench, c->tach_worm, &bto, bench_names + 1, np, orders, no, t->from_s, t->to_s, jobs);
    if (te == NULL) {
        rc = gb_error_prefix("run-up test '%s': bench recording '%s': ", t->name, t->recording);
        goto done;
    }
    r->exp_min_rpm = te->min_rpm;
    r->exp_max_rpm = te->max_rpm;
    double span = (te->max_rpm - te->min_rpm) / te->mean_rpm;
    if (span < RUNUP_MIN_SPAN) {
        rc = gb_error_set(GB_EDATA, "%s:%d: test '%s' is declared a run-up but its worm tach '%s' "
                          "measures a steady %.6g to %.6g rpm (%.3g %% of the mean, less than %g %%): "
                          "declare it steady (worm_speed_rpm, no kind = runup or speed_profile) or "
                          "give the run-up's recording", c->path,
                          t->speed_profile_line ? t->speed_profile_line : t->kind_line ? t->kind_line
                                                                                     : t->line,
                          t->name, c->tach_worm, te->min_rpm, te->max_rpm, 100.0 * span,
                          100.0 * RUNUP_MIN_SPAN);
        goto done;
    }
    if (te->channels[0].n_points < 4) {
        rc = gb_error_set(GB_EDATA, "%s:%d: run-up test '%s': %zu order-tracking windows in the "
                          "recording, at least 4 needed (a longer run-up)", c->path, t->line, t->name,
                          te->channels[0].n_points);
        goto done;
    }
    /* the model over the same speed law */
    if (t->speed_profile != NULL) {
        snprintf(r->speed_law, sizeof r->speed_law, "%s", t->speed_profile);
    } else if ((rc = fit_ramp(c, t, &te->channels[0], r->duration_s, r)) != GB_OK) {
        goto done;
    }
    gb_params p = c->params;
    snprintf(p.speed_profile, sizeof p.speed_profile, "%s", r->speed_law);
    p.speed_ripple_fraction = p.speed_ripple_Hz = p.speed_ripple_order = 0.0;
    p.gear_torque_Nm = t->gear_torque_Nm;
    p.duration_s = r->duration_s;
    rc = gb_simulate(&p, &sim, NULL, NULL);
    if (rc != GB_OK) {
        gb_error_prefix("run-up test '%s': simulation over '%s' at %g N m: ", t->name, r->speed_law,
                        t->gear_torque_Nm);
        goto done;
    }
    gb_tach_options mto;
    gb_tach_options_init(&mto, c->params.worm_ppr);
    tn = track(sim, "tach_worm", &mto, model_names, np, orders, no, t->from_s, t->to_s, jobs);
    if (tn == NULL) {
        rc = gb_error_prefix("run-up test '%s': simulated recording: ", t->name);
        goto done;
    }
    r->num_min_rpm = tn->min_rpm;
    r->num_max_rpm = tn->max_rpm;

    /* the TE, when the bench recording has the gear tach too */
    const char *gname = c->tach_gear;
    gb_read_options rg = { .format = GB_FORMAT_AUTO, .channels = &gname, .n_channels = 1 };
    bench_gear = gb_recording_read(t->recording, &rg);
    if (bench_gear == NULL && gb_error_code() != GB_ENOTFOUND) {
        rc = gb_error_prefix("%s:%d: run-up test '%s': ", c->path, t->recording_line, t->name);
        goto done;
    }
    gb_error_clear();
    if (bench_gear != NULL) {
        gb_channel tg, mw, mg;
        if ((rc = gb_recording_get(bench_gear, c->tach_gear, &tg)) != GB_OK ||
            (rc = gb_recording_get(sim, "tach_worm", &mw)) != GB_OK ||
            (rc = gb_recording_get(sim, "tach_gear", &mg)) != GB_OK)
            goto done;
        int gppr = c->gear_ppr > 0 ? c->gear_ppr : tg.ppr > 0 ? tg.ppr : c->params.gear_ppr;
        gb_tach_options bgo, mgo;
        bench_tach(v, gppr, &bgo);
        bgo.tape_angles = v->gear_tape_angles != NULL && v->gear_tape_ppr == gppr ? v->gear_tape_angles
                                                                                  : NULL;
        gb_tach_options_init(&mgo, c->params.gear_ppr);
        if ((rc = te_track(v, &tw, &tg, &bto, &bgo, orders, no, t->from_s, t->to_s, &te_exp)) != GB_OK) {
            gb_error_prefix("run-up test '%s': bench recording '%s': ", t->name, t->recording);
            goto done;
        }
        if ((rc = te_track(v, &mw, &mg, &mto, &mgo, orders, no, t->from_s, t->to_s, &te_num)) != GB_OK) {
            gb_error_prefix("run-up test '%s': simulated recording: ", t->name);
            goto done;
        }
        has_te = 1;
    }

    /* the common speed grid: where every cut has windows */
    double lo = -INFINITY, hi = INFINITY;
    for (int side = 0; side < 2 + 2 * has_te; side++) {
        const gb_ordertrack_channel *ch = side == 0 ? &te->channels[0] : side == 1 ? &tn->channels[0]
                                          : side == 2 ? &te_exp : &te_num;
        double a = INFINITY, b = -INFINITY;
        for (size_t i = 0; i < ch->n_points; i++) {
            a = fmin(a, ch->rpm[i]);
            b = fmax(b, ch->rpm[i]);
        }
        lo = fmax(lo, a);
        hi = fmin(hi, b);
    }
    if (!(hi > lo)) {
        rc = gb_error_set(GB_EDATA, "run-up test '%s': the bench (%.6g to %.6g rpm) and the model "
                          "(%.6g to %.6g rpm) share no speed range", t->name, r->exp_min_rpm,
                          r->exp_max_rpm, r->num_min_rpm, r->num_max_rpm);
        goto done;
    }
    size_t ng = te->channels[0].n_points;
    ng = ng < RUNUP_GRID_MIN ? RUNUP_GRID_MIN : ng > RUNUP_GRID_MAX ? RUNUP_GRID_MAX : ng;
    r->n_grid = ng;
    r->rpm = malloc(ng * sizeof *r->rpm);
    r->n_cuts = (np + (size_t)has_te) * no;
    r->cuts = calloc(r->n_cuts, sizeof *r->cuts);
    scratch = malloc(4 * ng * sizeof *scratch);
    if (r->rpm == NULL || r->cuts == NULL || scratch == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    for (size_t g = 0; g < ng; g++)
        r->rpm[g] = lo + (hi - lo) * (double)g / (double)(ng - 1);
    r->pass = 1;
    double best = -1.0;
    gb_cot_options cot;
    gb_cot_options_init(&cot);
    const size_t window_revs = cot.window_revs;   /* what gb_ordertrack_run used */
    for (size_t k = 0; k < np + (size_t)has_te; k++) {
        const gb_ordertrack_channel *ce = k < np ? &te->channels[k] : &te_exp;
        const gb_ordertrack_channel *cn = k < np ? &tn->channels[k] : &te_num;
        for (size_t j = 0; j < no; j++) {
            gb_runup_cut *cu = &r->cuts[k * no + j];
            cu->pair = k;
            cu->multiple = c->runup_orders[j];
            cu->order = orders[j];
            cu->exp = malloc(ng * sizeof *cu->exp);
            cu->num = malloc(ng * sizeof *cu->num);
            cu->excluded = malloc(ng);
            if (cu->exp == NULL || cu->num == NULL || cu->excluded == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                goto done;
            }
            if ((rc = cut_on_grid(ce, no, j, r->rpm, ng, cu->exp)) != GB_OK ||
                (rc = cut_on_grid(cn, no, j, r->rpm, ng, cu->num)) != GB_OK)
                goto done;
            exclude_lines(r->rpm, ng, orders[j], c->line_frequency_hz, window_revs, cu->excluded);
            judge_cut(&c->tol, r->rpm, ng, cu, scratch);
            if (cu->correlation_pass == 0 || cu->peak_speed_pass == 0 || cu->peak_ratio_pass == 0)
                r->pass = 0;
        }
        /* the maps show the pair whose model mesh-order cut is the largest (the y
         * direction on the paper's gearbox) */
        if (k < np && r->cuts[k * no].num_median > best) {
            best = r->cuts[k * no].num_median;
            r->map_pair = k;
        }
    }
    double orders_max = fmax(10.0, 4.0 * orders[0]);
    for (size_t j = 0; j < no; j++)
        orders_max = fmax(orders_max, 2.0 * orders[j]);
    r->exp_map = map_of(bench, c->tach_worm, &bto, c->pairs[r->map_pair].bench, orders_max, t->from_s,
                        t->to_s, jobs, 0);
    if (r->exp_map == NULL) {
        rc = gb_error_prefix("run-up test '%s': order map of '%s': ", t->name, c->pairs[r->map_pair].bench);
        goto done;
    }
    r->num_map = map_of(sim, "tach_worm", &mto, c->pairs[r->map_pair].model, orders_max, t->from_s,
                        t->to_s, jobs, 0);
    if (r->num_map == NULL) {
        rc = gb_error_prefix("run-up test '%s': order map of the model's '%s': ", t->name,
                             c->pairs[r->map_pair].model);
        goto done;
    }
    rc = campbell_of(v, t, bench, &bto, &p, jobs, r);
    if (rc == GB_EDATA || rc == GB_EINVAL) {
        /* the diagram is not judged: a recording check 3 can judge keeps its verdict */
        snprintf(r->campbell_note, sizeof r->campbell_note, "%s", gb_error_message());
        gb_ordermap_result_destroy(r->campbell_map);
        gb_campbell_destroy(r->campbell);
        r->campbell_map = NULL;
        r->campbell = NULL;
        gb_error_clear();
        rc = GB_OK;
    }
done:
    r->seconds = now_s() - t0;
    free(scratch);
    free(te_exp.rpm);
    free(te_exp.amplitude);
    free(te_num.rpm);
    free(te_num.amplitude);
    gb_recording_destroy(bench_gear);
    gb_ordertrack_result_destroy(te);
    gb_ordertrack_result_destroy(tn);
    gb_recording_destroy(bench);
    gb_recording_destroy(sim);
    free(bench_names);
    free(model_names);
    return rc;
}

int gb_validate_runups(gb_validation *v, int jobs)
{
    const gb_campaign *c = v->campaign;
    if (c->n_runups == 0)
        return GB_OK;
    v->runups = calloc(c->n_runups, sizeof *v->runups);
    if (v->runups == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    v->n_runups = c->n_runups;
    for (size_t i = 0; i < c->n_runups; i++) {
        int rc = runup_one(v, i, jobs > 0 ? jobs : 0, &v->runups[i]);
        if (rc != GB_OK)
            return rc;
    }
    return GB_OK;
}
