/* The transmission-error pipeline (docs/tach.md "The TE pipeline", paper Eq. 22): speed
 * ratio check, analysis window, TE on the worm's angle grid, TSA, orders, index and the
 * uncorrected-tape warnings. One function for the `te` command and for validation. */
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "chain_internal.h"
#include "dsp/tach_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *gb_te_tape_name(gb_te_tape tape)
{
    switch (tape) {
    case GB_TE_TAPE_UNCORRECTED: return "uncorrected";
    case GB_TE_TAPE_CALIBRATED: return "calibrated";
    case GB_TE_TAPE_CORRECTED: return "corrected";
    }
    return "?";
}

void gb_te_options_init(gb_te_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    opt->geom.lead_angle_rad = NAN;
    opt->samples_per_rev = 1024;
    opt->to_s = INFINITY;
    opt->max_ratio_error = 0.01;
    opt->worm_name = "worm";
    opt->gear_name = "gear";
}

void gb_te_result_destroy(gb_te_result *res)
{
    if (res == NULL)
        return;
    free(res->te);
    free(res->t_query);
    free(res->tsa);
    free(res->orders);
    free(res);
}

/* 1. the two tachs must turn at the gearbox's ratio */
static int check_ratio(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt,
                       gb_te_result *r)
{
    const gb_te_geometry *g = &opt->geom;
    const double wrpm = gb_tach_mean_rpm(worm), grpm = gb_tach_mean_rpm(gear);
    const double ratio = wrpm / grpm, expect = (double)g->gear_teeth / (double)g->worm_starts;
    r->speed_ratio = ratio;
    r->gear_mean_rpm = grpm;
    if (fabs(ratio / expect - 1.0) <= opt->max_ratio_error || isinf(opt->max_ratio_error))
        return GB_OK;
    if (fabs(ratio * expect - 1.0) <= opt->max_ratio_error)
        return gb_error_set(GB_EDATA, "the tachs look swapped: --worm-tach %s is turning %.4g times "
                            "slower than --gear-tach %s (%.6g rpm and %.6g rpm; Z_g/Z_w = %d/%d): "
                            "exchange the two channels", opt->worm_name, grpm / wrpm, opt->gear_name,
                            wrpm, grpm, g->gear_teeth, g->worm_starts);
    return gb_error_set(GB_EDATA, "the measured speed ratio worm/gear is %.6g (--worm-tach %s "
                        "%.6g rpm, --gear-tach %s %.6g rpm) but Z_g/Z_w = %d/%d = %.6g (%.2f %% "
                        "off, more than %g %%): check the tachs' ppr (--worm-ppr, --gear-ppr) and "
                        "the gearbox (--gear-teeth, --worm-starts, --params)", ratio, opt->worm_name,
                        wrpm, opt->gear_name, grpm, g->gear_teeth, g->worm_starts, expect,
                        100.0 * (ratio / expect - 1.0), 100.0 * opt->max_ratio_error);
}

/* 2. the window (docs/tach.md "The analysis window"): the whole worm revolutions from
 * a stripe-0 edge whose edges lie within the gear tach's edges and within [from_s, to_s]
 * (the chain's rule, gb_chain_choose_revolutions), and their grid of S points per
 * revolution */
static int choose_window(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt,
                         gb_te_result *r)
{
    const double *tw = gb_tach_edge_times(worm), *tg = gb_tach_edge_times(gear);
    const double *aw = gb_tach_edge_angles(worm);
    const size_t nw = gb_tach_edge_count(worm), ng = gb_tach_edge_count(gear);
    const size_t S = opt->samples_per_rev, P = (size_t)gb_tach_ppr(worm);
    const double lo = fmax(opt->from_s, tg[0]), hi = fmin(opt->to_s, tg[ng - 1]);
    size_t k0 = 0;
    const size_t R = gb_chain_choose_revolutions(worm, lo, hi, &k0);
    if (R == 0) {
        size_t s0 = (P - (size_t)gb_tach_first_stripe(worm) % P) % P;
        if (opt->from_s > 0.0 || isfinite(opt->to_s))
            return gb_error_set(GB_EDATA, "no whole worm revolution lies within --from %g s --to %g s "
                                "(the worm tach's revolutions span %.6f to %.6f s)", opt->from_s,
                                opt->to_s, tw[s0 < nw ? s0 : 0], tw[nw - 1]);
        return gb_error_set(GB_EDATA, "not one whole revolution of the worm tach '%s' lies within the "
                            "edges of the gear tach '%s' (worm %.6f to %.6f s, gear %.6f to %.6f s)",
                            opt->worm_name, opt->gear_name, tw[0], tw[nw - 1], tg[0], tg[ng - 1]);
    }
    if (R > SIZE_MAX / sizeof(double) / 2 / S)
        return gb_error_set(GB_ENOMEM, "angle grid too large (%zu revolutions of %zu points)", R, S);
    r->revolutions = R;
    r->theta_start = aw[k0];
    r->first_edge_s = tw[k0];
    r->last_edge_s = tw[k0 + R * P];
    if (opt->drop_signal)
        return GB_OK;   /* the grid's times are made a block at a time (compute_te_blocks) */
    r->t_query = malloc(R * S * sizeof *r->t_query);
    if (r->t_query == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    return gb_shaft_angle_times_uniform(gb_tach_shaft_angle(worm), r->theta_start, S, R * S,
                                        r->t_query);
}

/* The grid in blocks of TE_BLOCK_POINTS points (whole revolutions, at least one) when
 * the signal is dropped: what the run holds besides the tachs. */
#define TE_BLOCK_POINTS 65536

/* revolutions per block at S points per revolution (at least one) */
static size_t te_block_revs(size_t S)
{
    return TE_BLOCK_POINTS / S > 0 ? TE_BLOCK_POINTS / S : 1;
}

/* One pass over the grid's blocks: their times (the whole grid's bits) and Eq. 22 before
 * the line removal; pass 1 removes the line (a, b, tc) and sums the revolutions into
 * r->tsa as gb_tsa_compute does (row 0 copied, the others added in order), so that the
 * TSA is the kept signal's to the bit. */
static int te_pass(const gb_tach *worm, gb_te_stream *st, const gb_te_options *opt, gb_te_result *r,
                   int pass, double a, double b, double tc, double *t, double *v, double *t_ends)
{
    const size_t S = opt->samples_per_rev, R = r->revolutions;
    const size_t B = te_block_revs(S);
    size_t piece = 0;
    for (size_t r0 = 0; r0 < R; r0 += B) {
        const size_t nb = R - r0 < B ? R - r0 : B, n = nb * S;
        int rc = gb_shaft_angle_times_uniform_range(gb_tach_shaft_angle(worm), r->theta_start, S,
                                                    r0 * S, r0 * S + n, t, &piece);
        if (rc == GB_OK)
            rc = gb_te_stream_raw(st, t, n, v);
        if (rc != GB_OK)
            return rc;
        if (r0 == 0)
            t_ends[0] = t[0];
        t_ends[1] = t[n - 1];
        if (pass == 0)
            continue;
        for (size_t k = 0; k < n; k++)
            v[k] -= a + b * (t[k] - tc);
        for (size_t q = 0; q < nb; q++) {
            const double *row = v + q * S;
            if (r0 + q == 0) {
                memcpy(r->tsa, row, S * sizeof *row);
                continue;
            }
            for (size_t j = 0; j < S; j++)
                r->tsa[j] += row[j];
        }
    }
    return GB_OK;
}

/* 3b. the TE's TSA without holding the TE: two passes over the grid's blocks (the line
 * needs every value first), the times and Eq. 22 made again in the second */
static int compute_te_blocks(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt,
                             gb_te_result *r, double *t_first, double *t_last)
{
    const size_t S = opt->samples_per_rev;
    const size_t B = te_block_revs(S);
    const size_t n = (r->revolutions < B ? r->revolutions : B) * S;
    double *t = malloc(n * sizeof *t), *v = malloc(n * sizeof *v);
    gb_te_stream *st = NULL;
    int rc = GB_OK;
    if (t == NULL || v == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    else if ((st = gb_te_stream_create(worm, gear, &opt->geom)) == NULL)
        rc = gb_error_code();
    double a = 0.0, b = 0.0, tc = 0.0, ends[2] = { 0.0, 0.0 };
    if (rc == GB_OK)
        rc = te_pass(worm, st, opt, r, 0, 0.0, 0.0, 0.0, t, v, ends);
    if (rc == GB_OK)
        rc = gb_te_stream_line(st, &a, &b, &tc);
    if (rc == GB_OK) {
        gb_te_stream_rewind(st);
        rc = te_pass(worm, st, opt, r, 1, a, b, tc, t, v, ends);
    }
    gb_te_stream_destroy(st);
    free(t);
    free(v);
    if (rc != GB_OK)
        return rc;
    const double inv = 1.0 / (double)r->revolutions;
    for (size_t j = 0; j < S; j++) {
        r->tsa[j] *= inv;
        if (!isfinite(r->tsa[j]))
            return gb_error_set(GB_EDATA, "the transmission error's TSA is not finite at grid "
                                "point %zu", j);
    }
    *t_first = ends[0];
    *t_last = ends[1];
    return GB_OK;
}

/* 3. the TE on the grid (or, with drop_signal, its TSA alone), orders and index */
static int compute_te(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt,
                      gb_te_result *r)
{
    const size_t S = opt->samples_per_rev, m = r->revolutions * S;
    r->tsa = malloc(S * sizeof *r->tsa);
    r->orders = malloc(S / 2 * sizeof *r->orders);
    if (!opt->drop_signal)
        r->te = malloc(m * sizeof *r->te);
    if (r->tsa == NULL || r->orders == NULL || (!opt->drop_signal && r->te == NULL))
        return gb_error_set(GB_ENOMEM, "out of memory");
    double t_first = 0.0, t_last = 0.0;
    int rc;
    if (opt->drop_signal) {
        rc = compute_te_blocks(worm, gear, opt, r, &t_first, &t_last);
    } else {
        rc = gb_te_compute(worm, gear, &opt->geom, r->t_query, m, r->te);
        if (rc == GB_OK)
            rc = gb_tsa_compute(r->te, r->revolutions, S, r->tsa);
        t_first = r->t_query[0];
        t_last = r->t_query[m - 1];
    }
    gb_orders *ord = NULL;
    if (rc == GB_OK && (ord = gb_orders_create(S)) == NULL)
        rc = gb_error_code();
    if (rc == GB_OK)
        rc = gb_orders_execute(ord, r->tsa, r->orders, NULL);
    gb_orders_destroy(ord);
    if (rc != GB_OK)
        return rc;
    r->index = r->orders[r->mesh_order];
    r->mean_rpm = m > 1 ? 60.0 * ((double)(m - 1) / (double)S) / (t_last - t_first)
                        : gb_tach_mean_rpm(worm);
    return GB_OK;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The order amplitudes of a tape's stripe deviations d[P] (mean removed): at the mesh
 * order of its shaft (*mesh_amp), and on the gear the median of the non-mesh orders
 * with the peak-to-peak and rms of what they leave (the mesh orders there are the TE
 * itself). GB_ENOMEM only. */
static int tape_orders(const double *d, double mean, int P, int is_gear, const gb_te_geometry *g,
                       double *mesh_amp, double *median, double *pp, double *rms)
{
    const int step = is_gear && g->gear_teeth % g->worm_starts == 0 ? g->gear_teeth / g->worm_starts : 1;
    double *resid = calloc((size_t)P, sizeof *resid), *other = malloc((size_t)P * sizeof *other);
    size_t other_n = 0;
    *mesh_amp = 0.0;
    for (int q = 1; q <= P / 2 && resid != NULL && other != NULL; q++) {
        double re = 0.0, im = 0.0;
        for (int k = 0; k < P; k++) {
            re += (d[k] - mean) * cos(2.0 * M_PI * q * k / P);
            im -= (d[k] - mean) * sin(2.0 * M_PI * q * k / P);
        }
        double amp = (2 * q == P ? 1.0 : 2.0) * hypot(re, im) / P;
        int mesh = step > 0 && q % step == 0;
        if (q == (is_gear ? g->gear_teeth : g->worm_starts))
            *mesh_amp = amp;
        if (is_gear && !mesh) {
            other[other_n++] = amp;
            for (int k = 0; k < P; k++)
                resid[k] += (2 * q == P ? 1.0 : 2.0) / P *
                            (re * cos(2.0 * M_PI * q * k / P) - im * sin(2.0 * M_PI * q * k / P));
        }
    }
    double lo = INFINITY, hi = -INFINITY, ss = 0.0;
    for (int k = 0; k < P; k++) {
        double v = is_gear && resid != NULL ? resid[k] : d[k] - mean;
        lo = fmin(lo, v);
        hi = fmax(hi, v);
        ss += v * v;
    }
    free(resid);
    *median = 0.0;
    if (other_n > 0) {
        qsort(other, other_n, sizeof *other, cmp_double);
        *median = other_n % 2 ? other[other_n / 2] : 0.5 * (other[other_n / 2 - 1] + other[other_n / 2]);
    }
    free(other);
    *pp = hi - lo;
    *rms = sqrt(ss / P);
    return GB_OK;
}

/* 4. The size of an uncorrected tape's own stripe errors, estimated from this record
 * (gb_tape_estimate over its whole revolutions), in metres of TE at its shaft: a worm
 * angle error d gives cos(phi_n) cos(lambda) R_g Z_w/Z_g d of TE, a gear angle error
 * cos(phi_n) cos(lambda) R_g d. On the gear, the mesh orders (multiples of Z_g/Z_w)
 * of the estimate are the TE itself and are left out; the tape's error there is taken
 * as the median amplitude of its other orders (a butt joint or printing errors are
 * broadband; a slow speed fluctuation, which biases a few low orders, is not). On
 * a 1-start worm every order is a mesh order: the estimate is taken whole (it holds
 * the worm's own synchronous speed fluctuation too). A warning when the tape's share
 * is more than 10 % of the TE's index or peak to peak. */
static void tape_warning(const gb_te_options *opt, gb_te_result *r, const gb_tach *t, int is_gear)
{
    const gb_te_geometry *g = &opt->geom;
    const int P = gb_tach_ppr(t);
    const size_t n = gb_tach_edge_count(t);
    if (P < 2 || n < 2 * (size_t)P + 1)
        return;   /* fewer than two revolutions: nothing to estimate from */
    double *st = malloc((size_t)P * sizeof *st), *d = malloc((size_t)P * sizeof *d);
    if (st == NULL || d == NULL || gb_tape_estimate(gb_tach_edge_times(t), n, P, st) != GB_OK) {
        free(st);
        free(d);
        gb_error_clear();
        return;
    }
    double mean = 0.0;
    for (int k = 0; k < P; k++) {
        d[k] = st[k] - 2.0 * M_PI * k / P;
        mean += d[k] / P;
    }
    const double K = cos(g->pressure_angle_rad) * cos(r->lead_angle_rad) * g->gear_radius_m *
                     (is_gear ? 1.0 : (double)g->worm_starts / g->gear_teeth);
    double mesh_amp, median, pp_rad, rms_rad;
    tape_orders(d, mean, P, is_gear, g, &mesh_amp, &median, &pp_rad, &rms_rad);
    free(st);
    free(d);
    const double at_mesh = K * (is_gear ? median : mesh_amp);
    const double pp_m = K * pp_rad;
    double te_lo = INFINITY, te_hi = -INFINITY;
    for (size_t j = 0; j < r->samples_per_rev; j++) {
        te_lo = fmin(te_lo, r->tsa[j]);
        te_hi = fmax(te_hi, r->tsa[j]);
    }
    const double index = r->index, te_pp = te_hi - te_lo;
    /* a gear tape's stripe errors off the mesh orders average out of the worm TSA: only
     * its mesh-order share counts there */
    if (!(at_mesh > 0.1 * index || (!is_gear && pp_m > 0.1 * te_pp)) || r->n_warnings >= 2)
        return;
    snprintf(r->warnings[r->n_warnings++], sizeof r->warnings[0],
             "the %s tape ('%s') is uncorrected and has stripe errors: estimated from this record, "
             "%.3g rad peak to peak (%.3g rad rms) from an ideal tape, i.e. %.3g m peak to peak and "
             "%.3g m at the mesh order of TE at the %s: %.0f %% of this TE's index (%.3g m, peak to "
             "peak %.3g m), so the TE may be mostly the tape's; give %s CALREC (a coast-down or "
             "unloaded run with the same tape)",
             is_gear ? "gear" : "worm", is_gear ? opt->gear_name : opt->worm_name, pp_rad, rms_rad,
             pp_m, at_mesh, is_gear ? "gear" : "worm", 100.0 * at_mesh / index, index, te_pp,
             is_gear ? "--gear-tape-calibration" : "--tape-calibration");
}

static int check_options(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt)
{
    if (worm == NULL || gear == NULL || opt == NULL || opt->worm_name == NULL || opt->gear_name == NULL)
        return gb_error_set(GB_EINVAL, "gb_te_run: NULL argument");
    const gb_te_geometry *g = &opt->geom;
    if (g->worm_starts < 1 || g->gear_teeth < 1)
        return gb_error_set(GB_EINVAL, "worm starts and gear teeth must be >= 1 (%d, %d)",
                            g->worm_starts, g->gear_teeth);
    const size_t S = opt->samples_per_rev;
    if (S < 4 || S % 2 != 0 || S > ((size_t)1 << 26))
        return gb_error_set(GB_EINVAL, "samples per revolution must be even and in [4, 2^26], not %zu", S);
    if ((size_t)g->worm_starts >= S / 2)
        return gb_error_set(GB_EINVAL, "the mesh order %d needs more than %zu samples per revolution",
                            g->worm_starts, S);
    if (!(opt->from_s < opt->to_s) || isnan(opt->from_s))
        return gb_error_set(GB_EINVAL, "the analysed span must end after it starts: from %g s to %g s",
                            opt->from_s, opt->to_s);
    if (!(opt->max_ratio_error >= 0.0))
        return gb_error_set(GB_EINVAL, "the largest speed ratio error must be >= 0, not %g",
                            opt->max_ratio_error);
    if (gb_tach_edge_count(worm) < 2 || gb_tach_edge_count(gear) < 2)
        return gb_error_set(GB_EDATA, "the transmission error needs two edges of each tach");
    return GB_OK;
}

gb_te_result *gb_te_run(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt)
{
    if (check_options(worm, gear, opt) != GB_OK)
        return NULL;
    gb_te_result *r = calloc(1, sizeof *r);
    if (r == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    const gb_te_geometry *g = &opt->geom;
    r->samples_per_rev = opt->samples_per_rev;
    r->mesh_order = (size_t)g->worm_starts;
    r->worm_tape = opt->worm_tape;
    r->gear_tape = opt->gear_tape;
    r->lead_angle_rad = gb_te_lead_angle(g);
    if (check_ratio(worm, gear, opt, r) != GB_OK || choose_window(worm, gear, opt, r) != GB_OK ||
        compute_te(worm, gear, opt, r) != GB_OK) {
        gb_te_result_destroy(r);
        return NULL;
    }
    if (opt->worm_tape_check && opt->worm_tape == GB_TE_TAPE_UNCORRECTED)
        tape_warning(opt, r, worm, 0);
    if (opt->gear_tape_check && opt->gear_tape == GB_TE_TAPE_UNCORRECTED)
        tape_warning(opt, r, gear, 1);
    const gb_pulse_report *pw = gb_tach_report(worm), *pg = gb_tach_report(gear);
    r->missing = pw->missing + pg->missing;
    r->extra = pw->extra + pg->extra;
    return r;
}
