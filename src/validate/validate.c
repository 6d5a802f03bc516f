/* Running a validation campaign (docs/validate.md, paper section 5.2.1 and Fig. 13): each
 * bench recording and the simulation of its operating point go through the very same
 * chain (gb_chain_run, the gear tach, the TE of Eq. 22, its TSA and orders); then check
 * 1 (TSA shapes) per test and check 2 (Index_TSA series over speed and torque).
 * Tests run in parallel (OpenMP); the library serialises FFTW planning itself
 * (src/dsp/fftw_plan.c), so whole chains run concurrently. */
#include "gearbench/validate.h"
#include "gearbench/bench.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/tach.h"
#include "validate_internal.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

double gb_validate_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void gb_validate_options_init(gb_validate_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    opt->write_report = 1;
}

/* What processing one recording needs; the same for bench and model except for the
 * channel names, the tape calibration (bench only) and where the ppr comes from. */
typedef struct proc_setup {
    const char *tach_worm, *tach_gear;
    const char *const *channels;
    size_t n_channels;
    int worm_ppr, gear_ppr;     /* 0: the channel's attribute, else the fallback */
    int worm_ppr_fallback, gear_ppr_fallback;
    const double *tape_angles;  /* worm stripes, or NULL */
    const double *gear_tape_angles; /* gear stripes, or NULL */
    int gear_tape_correction;
    gb_pulse_policy policy;
    double threshold, hysteresis, tolerance;   /* the tach options of both tachs */
    int falling;
    int ppr_override;           /* worm_ppr/gear_ppr may contradict the attributes */
    const char *campaign_path;  /* for messages naming the line of worm_ppr/gear_ppr */
    int worm_ppr_line, gear_ppr_line;
    double from_s, to_s;        /* the analysed span (the chain's from_s/to_s) */
    size_t samples_per_rev, mesh_order;
    gb_te_geometry geom;
    double *noise;              /* NULL, or [1 + n_channels]: the spread between revolutions
                                   of the TE's and each channel's TSA (gb_validate_bench_noise) */
    double *te_order_noise;     /* NULL, or [S/2 - 1]: the TE TSA's orders' (gb_validate_bench_noise) */
} proc_setup;

/* The standard error of a TSA sample from the revolutions it averages (docs/fit.md,
 * "Weights"): sqrt(mean_j var_r(x_r[j]) / R), var with R - 1; NAN for R < 2. */
static double tsa_noise(const double *x, const double *tsa, size_t R, size_t S)
{
    if (x == NULL || R < 2)
        return NAN;
    double ss = 0.0;
    for (size_t r = 0; r < R; r++)
        for (size_t j = 0; j < S; j++) {
            double d = x[r * S + j] - tsa[j];
            ss += d * d;
        }
    return sqrt(ss / ((double)(R - 1) * (double)S) / (double)R);
}

/* (validate_internal.h) */
void gb_validate_dft_orders(const double *x, size_t S, size_t K, const double *cos_t,
                            const double *sin_t, double *out)
{
    for (size_t k = 1; k <= K; k++) {
        double re = 0.0, im = 0.0;
        size_t m = 0;
        for (size_t j = 0; j < S; j++) {
            re += x[j] * cos_t[m];
            im -= x[j] * sin_t[m];
            m += k;
            if (m >= S)
                m -= S;
        }
        out[2 * (k - 1)] = re;
        out[2 * (k - 1) + 1] = im;
    }
}

/* The standard error of the real and imaginary parts of each order k = 1..S/2 - 1 of a
 * TSA (its unnormalised DFT X_k = sum_j tsa[j] e^{-2 pi i j k / S}) from the R
 * revolutions x[R S] it averages (docs/fit.md, "Weights"): out[k - 1] =
 * sqrt(sum_r |X_rk - X_k|^2 / (2 (R - 1) R)), re and im pooled. A white noise whose
 * TSA sample has the standard error s gives s sqrt(S / 2) at every order; the TE's is
 * not white (a spline through the tachs' edges: most of it at the low orders), and is
 * weighted where it is. All NAN for R < 2. GB_ENOMEM. */
static int tsa_order_noise(const double *x, const double *tsa, size_t R, size_t S, double *out)
{
    const size_t K = S / 2 - 1;
    if (x == NULL || R < 2) {
        for (size_t k = 0; k < K; k++)
            out[k] = NAN;
        return GB_OK;
    }
    double *ct = malloc(S * sizeof *ct), *st = malloc(S * sizeof *st);
    double *d = malloc(S * sizeof *d), *X = malloc(2 * K * sizeof *X);
    if (ct == NULL || st == NULL || d == NULL || X == NULL) {
        free(ct);
        free(st);
        free(d);
        free(X);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t m = 0; m < S; m++) {
        ct[m] = cos(2.0 * M_PI * (double)m / (double)S);
        st[m] = sin(2.0 * M_PI * (double)m / (double)S);
    }
    for (size_t k = 0; k < K; k++)
        out[k] = 0.0;
    for (size_t r = 0; r < R; r++) {
        for (size_t j = 0; j < S; j++)
            d[j] = x[r * S + j] - tsa[j];
        gb_validate_dft_orders(d, S, K, ct, st, X);
        for (size_t k = 0; k < K; k++)
            out[k] += X[2 * k] * X[2 * k] + X[2 * k + 1] * X[2 * k + 1];
    }
    for (size_t k = 0; k < K; k++)
        out[k] = sqrt(out[k] / (2.0 * (double)(R - 1) * (double)R));
    free(ct);
    free(st);
    free(d);
    free(X);
    return GB_OK;
}

static void tach_setup(const proc_setup *ps, int ppr, gb_tach_options *o)
{
    gb_tach_options_init(o, ppr);
    o->policy = ps->policy;
    o->tolerance = ps->tolerance;
    o->edges.threshold = ps->threshold;
    o->edges.hysteresis = ps->hysteresis;
    o->edges.polarity = ps->falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
}

/* a ppr the campaign gives that the channel's attribute contradicts */
static int ppr_contradiction(const proc_setup *ps, const gb_channel *ch, int given, const char *key,
                             int line)
{
    if (given <= 0 || ch->ppr <= 0 || ch->ppr == given || ps->ppr_override)
        return GB_OK;
    return gb_error_set(GB_ECONFIG, "%s:%d: channel '%s' has ppr %d in the file; %s = %d contradicts "
                        "it: set ppr_override = yes to use %d", ps->campaign_path, line, ch->name,
                        ch->ppr, key, given, given);
}

static void run_result_free(gb_run_result *r)
{
    gb_chain_result_destroy(r->chain);
    gb_tach_destroy(r->gear_tach);
    free(r->te_tsa);
    free(r->te_orders);
    free(r->ias_t);
    free(r->ias_rpm);
    memset(r, 0, sizeof *r);
}

static int resolve_ppr(int given, const gb_channel *ch, int fallback)
{
    if (given > 0)
        return given;
    if (ch->ppr > 0)
        return ch->ppr;
    return fallback;
}

static int process_recording(const gb_recording *rec, const proc_setup *ps, gb_run_result *out)
{
    memset(out, 0, sizeof *out);
    const size_t S = ps->samples_per_rev;
    gb_channel tw, tg;
    if (gb_recording_get(rec, ps->tach_worm, &tw) != GB_OK ||
        gb_recording_get(rec, ps->tach_gear, &tg) != GB_OK)
        return gb_error_code();
    if (ppr_contradiction(ps, &tw, ps->worm_ppr, "worm_ppr", ps->worm_ppr_line) != GB_OK ||
        ppr_contradiction(ps, &tg, ps->gear_ppr, "gear_ppr", ps->gear_ppr_line) != GB_OK)
        return GB_ECONFIG;
    out->worm_ppr = resolve_ppr(ps->worm_ppr, &tw, ps->worm_ppr_fallback);
    out->gear_ppr = resolve_ppr(ps->gear_ppr, &tg, ps->gear_ppr_fallback);
    if (ps->tape_angles != NULL && ps->worm_ppr_fallback != out->worm_ppr)
        return gb_error_set(GB_EDATA, "the worm tape has %d ppr here but %d in the tape calibration",
                            out->worm_ppr, ps->worm_ppr_fallback);
    if (ps->gear_tape_angles != NULL && ps->gear_ppr_fallback != out->gear_ppr)
        return gb_error_set(GB_EDATA, "the gear tape has %d ppr here but %d in the tape calibration",
                            out->gear_ppr, ps->gear_ppr_fallback);

    gb_chain_options co;
    gb_chain_options_init(&co);
    co.tach = ps->tach_worm;
    tach_setup(ps, out->worm_ppr, &co.tach_opt);
    co.tach_opt.tape_angles = ps->tape_angles;
    co.from_s = ps->from_s;
    co.to_s = ps->to_s;
    co.samples_per_rev = S;
    co.mesh_order = ps->mesh_order;
    co.channels = ps->channels;
    co.n_channels = ps->n_channels;
    co.keep_angle_signals = ps->noise != NULL;
    out->chain = gb_chain_run(rec, &co);
    if (out->chain == NULL)
        return gb_error_code();
    if (ps->noise != NULL)
        for (size_t k = 0; k < ps->n_channels; k++)
            ps->noise[1 + k] = tsa_noise(out->chain->channels[k].angle, out->chain->channels[k].tsa,
                                         out->chain->revolutions, S);

    gb_tach_options go;
    tach_setup(ps, out->gear_ppr, &go);
    go.tape_angles = ps->gear_tape_angles;
    go.tape_correction = ps->gear_tape_angles == NULL && ps->gear_tape_correction;
    out->gear_tach = gb_tach_from_pulses(tg.data, tg.length, tg.sample_rate, &go);
    if (out->gear_tach == NULL)
        return gb_error_prefix("tach channel '%s': ", tg.name);
    out->gear_mean_rpm = gb_tach_mean_rpm(out->gear_tach);

    /* the TE: the one pipeline the `te` command runs too (docs/tach.md) */
    const gb_chain_result *cr = out->chain;
    gb_te_options to;
    gb_te_options_init(&to);
    to.geom = ps->geom;
    to.samples_per_rev = S;
    to.from_s = ps->from_s;
    to.to_s = ps->to_s;
    to.max_ratio_error = INFINITY;   /* a wrong ppr is the speed check's failed test, not an error */
    /* the TSA, orders and index are what the checks use; the noise needs the revolutions
     * (the same TSA to the bit either way: docs/tach.md, "The TE in bounded memory").
     * Until this kept them, the TE's noise was never measured (NAN, so the floor) */
    to.drop_signal = ps->noise == NULL;
    to.worm_name = tw.name;
    to.gear_name = tg.name;
    to.worm_tape = ps->tape_angles != NULL ? GB_TE_TAPE_CALIBRATED : GB_TE_TAPE_UNCORRECTED;
    to.gear_tape = ps->gear_tape_angles != NULL ? GB_TE_TAPE_CALIBRATED
                   : go.tape_correction ? GB_TE_TAPE_CORRECTED : GB_TE_TAPE_UNCORRECTED;
    gb_te_result *te = gb_te_run(cr->tach, out->gear_tach, &to);
    if (te == NULL)
        return gb_error_prefix("transmission error: ");
    out->te_revolutions = te->revolutions;
    if (ps->noise != NULL)
        ps->noise[0] = tsa_noise(te->te, te->tsa, te->revolutions, S);
    if (ps->te_order_noise != NULL && tsa_order_noise(te->te, te->tsa, te->revolutions, S,
                                                      ps->te_order_noise) != GB_OK) {
        gb_te_result_destroy(te);
        return GB_ENOMEM;
    }
    out->te_tsa = te->tsa;
    out->te_orders = te->orders;
    out->te_index = te->index;
    te->tsa = te->orders = NULL;   /* now the run result's */
    gb_te_result_destroy(te);
    if (gb_tach_ias(cr->tach, &out->ias_t, &out->ias_rpm, &out->n_ias) != GB_OK)
        return gb_error_prefix("tach channel '%s': ", tw.name);
    return GB_OK;
}

/* zero mean, unit peak (what check 1 compares); all NAN when constant */
static void unit_shape(const double *x, size_t n, double *out)
{
    double mean = 0.0, peak = 0.0;
    for (size_t i = 0; i < n; i++)
        mean += x[i];
    mean /= (double)n;
    for (size_t i = 0; i < n; i++)
        if (fabs(x[i] - mean) > peak)
            peak = fabs(x[i] - mean);
    for (size_t i = 0; i < n; i++)
        out[i] = peak > 0.0 ? (x[i] - mean) / peak : NAN;
}

static double rms_about_mean(const double *x, size_t n)
{
    double mean = 0.0, ss = 0.0;
    for (size_t i = 0; i < n; i++)
        mean += x[i];
    mean /= (double)n;
    for (size_t i = 0; i < n; i++)
        ss += (x[i] - mean) * (x[i] - mean);
    return sqrt(ss / (double)n);
}

static int shape_of(const double *exp, const double *num, size_t n, gb_shape_metrics *m,
                    double *aligned)
{
    int rc = gb_shape_compare(exp, num, n, m, aligned);
    if (rc != GB_OK) {
        m->correlation = m->nrmse = m->shift_deg = NAN;
        m->shift_samples = 0;
    }
    return rc;
}

typedef struct shared_setup {
    const gb_campaign *c;
    const gb_validation *v;
    proc_setup bench, model;
    const char **read_names;   /* tach_worm, tach_gear, the bench channels */
    size_t n_read;
} shared_setup;

/* A bench recording that lacks a channel is a campaign error: name the line. */
static int missing_channel(const gb_campaign *c, const gb_campaign_test *t, const shared_setup *ss)
{
    char libmsg[512];
    for (size_t i = 0; i < ss->n_read; i++) {
        gb_read_options ro = { .format = GB_FORMAT_AUTO, .channels = &ss->read_names[i], .n_channels = 1 };
        gb_recording *r = gb_recording_read(t->recording, &ro);
        if (r != NULL) {
            gb_recording_destroy(r);
            continue;
        }
        if (gb_error_code() != GB_ENOTFOUND)
            return gb_error_code();
        snprintf(libmsg, sizeof libmsg, "%s", gb_error_message());
        int line;
        const char *what;
        if (i == 0) {
            line = c->tach_worm_line ? c->tach_worm_line : t->recording_line;
            what = "tach_worm";
        } else if (i == 1) {
            line = c->tach_gear_line ? c->tach_gear_line : t->recording_line;
            what = "tach_gear";
        } else {
            line = c->pairs[i - 2].line;
            what = "[pairs]";
        }
        return gb_error_set(GB_ECONFIG, "%s:%d: test '%s': channel '%s' (%s) is not in the recording: %s",
                            c->path, line, t->name, ss->read_names[i], what, libmsg);
    }
    return gb_error_set(GB_ECONFIG, "%s:%d: test '%s': a channel is missing from '%s'", c->path,
                        t->recording_line, t->name, t->recording);
}

static void test_result_free(gb_test_result *t)
{
    run_result_free(&t->exp);
    run_result_free(&t->num);
    free(t->te_exp_n);
    free(t->te_num_n);
    free(t->pairs);
    free(t->line_orders);
    memset(t, 0, sizeof *t);
}

/* The declared gear_torque_Nm against the bench recording's /meta torque_Nm (written by
 * gearbench synth and simulate, and by a bench that logs its torque transducer's mean):
 * within max(torque_deviation_max * |declared|, torque_deviation_floor_Nm). */
static void torque_check(const gb_campaign *c, const gb_campaign_test *t, const gb_recording *bench,
                         gb_test_result *tr)
{
    const gb_tolerances *tol = &c->tol;
    double rec = NAN;
    tr->torque_note[0] = '\0';
    if (gb_recording_get_meta_number(bench, "torque_Nm", &rec) != GB_OK || !isfinite(rec))
        rec = NAN;
    gb_error_clear();
    tr->recorded_torque_Nm = rec;
    double frac = tol->torque_deviation_max, floor_Nm = tol->torque_deviation_floor_Nm;
    double tq = NAN;
    if (!isnan(frac))
        tq = frac * fabs(t->gear_torque_Nm);
    if (!isnan(floor_Nm))
        tq = isnan(tq) ? floor_Nm : fmax(tq, floor_Nm);
    tr->torque_tolerance_Nm = tq;
    if (isnan(rec) || isnan(tq)) {
        tr->torque_pass = -1;
        return;
    }
    double dev = rec - t->gear_torque_Nm;
    tr->torque_pass = fabs(dev) <= tq;
    if (!tr->torque_pass)
        snprintf(tr->torque_note, sizeof tr->torque_note,
                 "declared gear_torque_Nm = %g (%s:%d) but the recording's /meta torque_Nm is %g "
                 "(%+.3g N m, more than %.3g N m): correct gear_torque_Nm or the recording",
                 t->gear_torque_Nm, c->path, t->torque_line, rec, dev, tq);
}

/* The parameters test t is simulated with: `base` at the test's operating point, the
 * campaign's sim_duration_s, lengthened when shorter than the gear tach needs. */
static void test_params(const gb_campaign *c, const gb_campaign_test *t, const gb_params *base,
                        gb_params *out)
{
    gb_params p = *base;
    p.worm_speed_rad_s = t->worm_speed_rpm * 2.0 * M_PI / 60.0;
    p.gear_torque_Nm = t->gear_torque_Nm;
    if (t->ripple_line) {
        /* the motor's ripple the bench ran with (docs/validate.md) */
        p.speed_ripple_fraction = t->speed_ripple_pct / 100.0;
        p.speed_ripple_order = t->speed_ripple_order;
        p.speed_ripple_Hz = 0.0;
    }
    if (isfinite(c->sim_duration_s))
        p.duration_s = c->sim_duration_s;
    /* the gear tach needs one whole gear revolution of pulses, plus the filter margins
     * and a worm revolution for the angle grid: lengthen a shorter simulation */
    double worm_rev_s = 60.0 / t->worm_speed_rpm;
    double gear_rev_s = worm_rev_s * (double)p.gear_teeth / (double)p.worm_starts;
    double need = 1.1 * gear_rev_s + 2.0 * worm_rev_s + 0.05;
    if (p.duration_s < need)
        p.duration_s = need;
    *out = p;
}

/* the sample rate of each pair's bench channel (what bounds the orders an FRF acts on) */
static void bench_rates(const gb_campaign *c, const gb_recording *bench, gb_test_result *tr)
{
    for (size_t k = 0; k < c->n_pairs; k++) {
        gb_channel ch;
        tr->pairs[k].bench_rate_Hz = gb_recording_get(bench, c->pairs[k].bench, &ch) == GB_OK
                                     ? ch.sample_rate : NAN;
    }
    gb_error_clear();
}

/* The model channels of the pairs with an FRF made zero-mean in the simulated recording,
 * before the chain: the FRF sets the mean to 0 anyway (an AC-coupled accelerometer), so
 * the chain need not carry a bearing force's static part (tens of N under a fluctuation
 * of mN) through its resampling. (On the shipped campaign the fit's chi2 is the same to
 * 6 digits either way: what decides its finite differences is the integrator's
 * tolerance, docs/fit.md.) */
static int housing_zero_mean(const gb_campaign *c, gb_recording *sim)
{
    if (c->housing_section_line == 0)
        return GB_OK;
    for (size_t k = 0; k < c->n_pairs; k++) {
        if (c->pairs[k].frf == NULL)
            continue;
        int idx = gb_recording_find(sim, c->pairs[k].model);
        gb_channel ch;
        if (idx < 0 || gb_recording_channel(sim, (size_t)idx, &ch) != GB_OK)
            continue;   /* the chain names the missing channel */
        double *y = malloc((ch.length ? ch.length : 1) * sizeof *y);
        char *unit = strdup(ch.unit != NULL ? ch.unit : "");
        if (y == NULL || unit == NULL) {
            free(y);
            free(unit);
            return gb_error_set(GB_ENOMEM, "out of memory");
        }
        double mean = 0.0;
        for (size_t i = 0; i < ch.length; i++)
            mean += ch.data[i];
        mean /= ch.length ? (double)ch.length : 1.0;
        for (size_t i = 0; i < ch.length; i++)
            y[i] = ch.data[i] - mean;
        double fs = ch.sample_rate;
        size_t n = ch.length;
        int rc = gb_recording_remove(sim, (size_t)idx);
        if (rc == GB_OK)
            rc = gb_recording_add_owned(sim, c->pairs[k].model, unit, fs, y, n);
        else
            free(y);
        free(unit);
        if (rc != GB_OK)
            return rc;
    }
    return GB_OK;
}

/* the model's forces through the pairs' housing FRFs (housing_path.c) */
static int housing_path(const gb_campaign *c, const gb_campaign_test *t, gb_test_result *tr)
{
    if (c->housing_section_line == 0)
        return GB_OK;
    double rates[64], *r = c->n_pairs <= 64 ? rates : malloc(c->n_pairs * sizeof *r);
    if (r == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t k = 0; k < c->n_pairs; k++) {
        r[k] = tr->pairs[k].bench_rate_Hz;
        if (gb_validate_housing_orders(c, k, t, r[k], c->samples_per_rev,
                                       &tr->pairs[k].housing_orders) != GB_OK) {
            if (r != rates)
                free(r);
            return gb_error_code();
        }
    }
    int rc = gb_validate_housing_apply(c, t, &tr->exp, r, &tr->num);
    if (r != rates)
        free(r);
    return rc;
}

/* check 1's magnitude ratio of a pair compared through an FRF (the units agree) */
static void pair_magnitude(const gb_campaign *c, size_t k, const double *exp_tsa, const double *num_tsa,
                           size_t S, gb_pair_result *pr)
{
    pr->magnitude_ratio = NAN;
    pr->magnitude_pass = -1;
    if (c->pairs[k].frf == NULL)
        return;
    double re = rms_about_mean(exp_tsa, S), rn = rms_about_mean(num_tsa, S);
    pr->magnitude_ratio = rn > 0.0 ? re / rn : NAN;
    double worse = pr->magnitude_ratio >= 1.0 ? pr->magnitude_ratio : 1.0 / pr->magnitude_ratio;
    pr->magnitude_pass = gb_validate_judge_max(worse, c->tol.channel_magnitude_ratio_max);
}

static int estimate_stripes_with(const gb_edge_options *eo, double tolerance, const gb_channel *ch, int ppr,
                                 gb_pulse_policy policy, const double *ref, double **angles, double *mean_rpm);

/* One tach channel of a simulated recording made again through a tape: the numerical
 * bench's pulses (gb_pulse_synthesize's defaults, as gb_simulate makes them) from the
 * recorded shaft angle, with the stripes `angles` (docs/fit.md, "The TE through the
 * calibration"). */
static int retach(gb_recording *sim, const char *tach, const char *theta, int ppr, const double *angles,
                  double phase)
{
    gb_channel th, tc;
    if (gb_recording_get(sim, theta, &th) != GB_OK || gb_recording_get(sim, tach, &tc) != GB_OK)
        return gb_error_code();
    double *x = malloc((tc.length ? tc.length : 1) * sizeof *x);
    if (x == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, ppr);
    so.stripe_angles = angles;
    so.phase = phase;
    const double fs = tc.sample_rate;
    const size_t n = tc.length;
    /* the shaft's sign does not matter: a decreasing angle is read along the rotation */
    int rc = gb_pulse_synthesize(th.data, th.length, th.sample_rate, x, n, fs, &so, NULL, NULL);
    if (rc != GB_OK) {
        free(x);
        return gb_error_prefix("%s through the calibrated tape: ", tach);
    }
    if ((rc = gb_recording_remove(sim, (size_t)gb_recording_find(sim, tach))) != GB_OK) {
        free(x);
        return rc;
    }
    if ((rc = gb_recording_add_owned(sim, tach, "V", fs, x, n)) != GB_OK)
        return rc;
    return gb_recording_set_ppr(sim, (size_t)gb_recording_find(sim, tach), ppr);
}

/* The model's worm tach through the bench's calibrated worm tape, when t calibrates it */
static int model_tachs(const gb_validation *v, const gb_model_tapes *t, gb_recording *sim)
{
    if (t == NULL || t->worm_angles == NULL)
        return GB_OK;
    return retach(sim, "tach_worm", "theta_worm", v->tape_ppr, v->tape_angles, v->model_tape_phase);
}

void gb_validate_model_tapes_free(gb_model_tapes *t)
{
    if (t == NULL)
        return;
    free(t->worm_angles);
    memset(t, 0, sizeof *t);
}

int gb_validate_model_tapes(const gb_validation *v, const gb_params *base, gb_model_tapes *out)
{
    memset(out, 0, sizeof *out);
    if (v->tape_angles == NULL)
        return GB_OK;
    const gb_campaign *c = v->campaign;
    if (!(v->calibration_rpm > 0.0) || !(v->calibration_duration_s > 0.0))
        return gb_error_set(GB_EDATA, "%s:%d: tape_calibration '%s': no speed (%g rpm) or length (%g s) "
                            "to simulate the model's calibration run with", c->path,
                            c->tape_calibration_line, c->tape_calibration, v->calibration_rpm,
                            v->calibration_duration_s);
    gb_params p = *base;
    p.worm_speed_rad_s = v->calibration_rpm * 2.0 * M_PI / 60.0;
    p.gear_torque_Nm = v->calibration_torque_Nm;
    p.speed_ripple_fraction = 0.0;   /* a calibration run has no ripple synchronous with a shaft */
    p.duration_s = v->calibration_duration_s;
    gb_recording *sim = NULL;
    int rc = gb_simulate(&p, &sim, NULL, NULL);
    gb_model_tapes t = { .worm_angles = NULL, .worm_ppr = v->tape_ppr };
    /* its worm pulses through the bench's calibrated worm tape (the gear tape's residual
     * is not modelled: docs/fit.md) */
    if (rc == GB_OK)
        rc = retach(sim, "tach_worm", "theta_worm", v->tape_ppr, v->tape_angles, v->model_tape_phase);
    /* estimated as the bench's are, with the numerical bench's tach options */
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.hysteresis = 0.1;
    gb_channel ch;
    if (rc == GB_OK && (rc = gb_recording_get(sim, "tach_worm", &ch)) == GB_OK)
        rc = estimate_stripes_with(&eo, 0.35, &ch, v->tape_ppr, c->pulses, v->tape_angles, &t.worm_angles,
                                   NULL);
    gb_recording_destroy(sim);
    if (rc != GB_OK) {
        gb_validate_model_tapes_free(&t);
        return gb_error_prefix("the model's calibration run (%.6g rpm, %g N m, %g s): ", v->calibration_rpm,
                               v->calibration_torque_Nm, v->calibration_duration_s);
    }
    *out = t;
    return GB_OK;
}

/* The worm orders 1..S/2 of test tr on a harmonic of the campaign's line_frequency_hz
 * (the line rule the fit uses, at the bench's mean speed and revolutions): *mask[S/2]
 * (NULL without a line frequency or with no such order) and tr->line_orders. */
static int line_orders_of(const gb_campaign *c, gb_test_result *tr, size_t S, unsigned char **mask)
{
    *mask = NULL;
    if (!(c->line_frequency_hz > 0.0))
        return GB_OK;
    const size_t K = S / 2;
    unsigned char *m = malloc(K);
    if (m == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    size_t n = gb_validate_line_orders(c->line_frequency_hz, tr->exp.chain->mean_rpm,
                                       tr->exp.chain->revolutions, K, m);
    if (n == 0) {
        free(m);
        return GB_OK;
    }
    tr->line_orders = malloc(n * sizeof *tr->line_orders);
    if (tr->line_orders == NULL) {
        free(m);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t k = 1; k <= K; k++)
        if (m[k - 1])
            tr->line_orders[tr->n_line_orders++] = k;
    *mask = m;
    return GB_OK;
}

/* One test: bench, simulation, model, check 1. Returns a code; the message is this
 * thread's. */
static int run_test(const shared_setup *ss, size_t index, gb_test_result *tr)
{
    const gb_campaign *c = ss->c;
    const gb_campaign_test *t = &c->tests[index];
    const size_t S = c->samples_per_rev, np = c->n_pairs;
    tr->test = t;
    tr->pairs = calloc(np, sizeof *tr->pairs);
    tr->te_exp_n = malloc(S * sizeof *tr->te_exp_n);
    tr->te_num_n = malloc(S * sizeof *tr->te_num_n);
    if (tr->pairs == NULL || tr->te_exp_n == NULL || tr->te_num_n == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");

    double t0 = gb_validate_now();
    gb_read_options ro = { .format = GB_FORMAT_AUTO, .channels = ss->read_names, .n_channels = ss->n_read };
    gb_recording *bench = gb_recording_read(t->recording, &ro);
    if (bench == NULL) {
        if (gb_error_code() == GB_ENOTFOUND)
            return missing_channel(c, t, ss);
        return gb_error_prefix("%s:%d: test '%s': ", c->path, t->recording_line, t->name);
    }
    /* the declared torque against the one the recording says it was made at */
    torque_check(c, t, bench, tr);
    bench_rates(c, bench, tr);
    proc_setup bs = ss->bench;
    bs.from_s = t->from_s;
    bs.to_s = t->to_s;
    int rc = process_recording(bench, &bs, &tr->exp);
    gb_recording_destroy(bench);
    if (rc == GB_ECONFIG)
        return gb_error_prefix("test '%s': ", t->name);
    if (rc == GB_EDATA && strstr(gb_error_message(), "a TSA needs a steady speed") != NULL)
        return gb_error_prefix("%s:%d: test '%s' is declared steady but its bench recording '%s' "
                               "is not (declare a run-up with kind = runup for check 3): ", c->path,
                               t->line, t->name, t->recording);
    if (rc != GB_OK)
        return gb_error_prefix("test '%s': bench recording '%s': ", t->name, t->recording);
    /* the recording must be at the operating point the model will simulate */
    tr->measured_rpm = tr->exp.chain->mean_rpm;
    tr->speed_pass = fabs(tr->measured_rpm / t->worm_speed_rpm - 1.0) <= GB_SPEED_CHECK_TOLERANCE;
    if (!tr->speed_pass)
        snprintf(tr->speed_note, sizeof tr->speed_note,
                 "declared worm_speed_rpm = %g (%s:%d) but the worm tach '%s' measures %.2f rpm "
                 "(%+.1f %%, more than %g %%): correct worm_speed_rpm or the recording", t->worm_speed_rpm,
                 c->path, t->speed_line, c->tach_worm, tr->measured_rpm,
                 100.0 * (tr->measured_rpm / t->worm_speed_rpm - 1.0), 100.0 * GB_SPEED_CHECK_TOLERANCE);
    double t1 = gb_validate_now();

    gb_params p;
    test_params(c, t, &c->params, &p);
    tr->sim_duration_s = p.duration_s;
    /* the numerical bench with the force contributions beside it (paper Table 8) */
    gb_recording *sim = NULL;
    rc = gb_contributions_simulate(&p, &sim, NULL, NULL);
    if (rc != GB_OK)
        return gb_error_prefix("test '%s': simulation at %g rpm, %g N m: ", t->name, t->worm_speed_rpm,
                               t->gear_torque_Nm);
    double t2 = gb_validate_now();
    /* the force contributions first: they need the forces' means, which the housing path
     * removes */
    gb_contrib_options cop;
    gb_contrib_options_init(&cop);
    cop.samples_per_rev = S;
    cop.mesh_order = ss->model.mesh_order;
    rc = gb_contributions_analyse(sim, &cop, &tr->contrib);
    if (rc != GB_OK)
        gb_error_prefix("force contributions: ");
    if (rc == GB_OK)
        rc = housing_zero_mean(c, sim);
    if (rc == GB_OK)
        rc = model_tachs(ss->v, &ss->v->model_tapes, sim);
    if (rc == GB_OK)
        rc = process_recording(sim, &ss->model, &tr->num);
    if (rc == GB_OK && (rc = housing_path(c, t, tr)) != GB_OK) {
        gb_recording_destroy(sim);
        return gb_error_code() == GB_ECONFIG ? rc : gb_error_prefix("test '%s': housing path: ", t->name);
    }
    gb_recording_destroy(sim);
    if (rc != GB_OK)
        return gb_error_prefix("test '%s': simulated recording: ", t->name);

    /* check 1: the TE, then the paired channels */
    unit_shape(tr->exp.te_tsa, S, tr->te_exp_n);
    if (shape_of(tr->exp.te_tsa, tr->num.te_tsa, S, &tr->te, tr->te_num_n) != GB_OK) {
        if (gb_error_code() != GB_EDATA)
            return gb_error_prefix("test '%s': check 1, TE: ", t->name);
        for (size_t j = 0; j < S; j++)
            tr->te_num_n[j] = NAN;
    }
    tr->te_correlation_pass = gb_validate_judge_min(tr->te.correlation, c->tol.te_correlation_min);
    tr->te_nrmse_pass = gb_validate_judge_max(tr->te.nrmse, c->tol.te_nrmse_max);
    double re = rms_about_mean(tr->exp.te_tsa, S), rn = rms_about_mean(tr->num.te_tsa, S);
    tr->te_magnitude_ratio = rn > 0.0 ? re / rn : NAN;
    double worse = tr->te_magnitude_ratio >= 1.0 ? tr->te_magnitude_ratio : 1.0 / tr->te_magnitude_ratio;
    tr->te_magnitude_pass = gb_validate_judge_max(worse, c->tol.te_magnitude_ratio_max);
    tr->pass = tr->speed_pass && tr->torque_pass != 0 && tr->te_correlation_pass != 0 &&
               tr->te_nrmse_pass != 0 && tr->te_magnitude_pass != 0;
    /* the channels' line pick-up left out on both sides, as the fit leaves it out (the
     * encoders' TE carries none) */
    unsigned char *line = NULL;
    double *ef = NULL, *nf = NULL;
    if ((rc = line_orders_of(c, tr, S, &line)) != GB_OK)
        return rc;
    if (line != NULL && ((ef = malloc(S * sizeof *ef)) == NULL || (nf = malloc(S * sizeof *nf)) == NULL)) {
        free(line);
        free(ef);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t k = 0; k < np; k++) {
        gb_pair_result *pr = &tr->pairs[k];
        const gb_chain_channel *ce = &tr->exp.chain->channels[k], *cn = &tr->num.chain->channels[k];
        pr->index_exp = ce->index;
        pr->index_num = cn->index;
        const double *et = ce->tsa, *nt = cn->tsa;
        if (line != NULL) {
            if ((rc = gb_validate_remove_orders(ce->tsa, S, line, S / 2, ef)) != GB_OK ||
                (rc = gb_validate_remove_orders(cn->tsa, S, line, S / 2, nf)) != GB_OK)
                break;
            et = ef;
            nt = nf;
        }
        rc = shape_of(et, nt, S, &pr->shape, NULL);
        if (rc != GB_OK && gb_error_code() != GB_EDATA) {
            rc = gb_error_prefix("test '%s': check 1, '%s': ", t->name, c->pairs[k].bench);
            break;
        }
        rc = GB_OK;
        int a = gb_validate_judge_min(pr->shape.correlation, c->tol.channel_correlation_min);
        int b = gb_validate_judge_max(pr->shape.nrmse, c->tol.channel_nrmse_max);
        pr->shape_pass = (a < 0 && b < 0) ? -1 : (a != 0 && b != 0);
        if (pr->shape_pass == 0)
            tr->pass = 0;
        pair_magnitude(c, k, et, nt, S, pr);
        if (pr->magnitude_pass == 0)
            tr->pass = 0;
    }
    free(line);
    free(ef);
    free(nf);
    if (rc != GB_OK)
        return rc;
    gb_error_clear();
    double t3 = gb_validate_now();
    tr->seconds_bench = t1 - t0;
    tr->seconds_sim = t2 - t1;
    tr->seconds_model = t3 - t2;
    return GB_OK;
}

/* The stripe geometry of one tape from the calibration recording: every whole
 * revolution of a steady run averaged (Resor et al. 2005). The pulse check is the
 * code-wheel one (gb_pulses_check_wheel): a tape's uneven stripes repeat every
 * revolution, as every other tach read with its ppr. */
static int estimate_stripes_with(const gb_edge_options *eo, double tolerance, const gb_channel *ch, int ppr,
                                 gb_pulse_policy policy, const double *ref, double **angles, double *mean_rpm)
{
    double *times = NULL;
    size_t count = 0;
    gb_pulse_report rep = { .missing = 0 };
    int rc = gb_edges_detect(ch->data, ch->length, ch->sample_rate, eo, &times, &count);
    if (rc == GB_OK)
        rc = gb_pulses_check_wheel(&times, &count, ppr, policy, tolerance, &rep);
    gb_pulse_report_clear(&rep);
    if (rc == GB_OK) {
        *angles = malloc((size_t)ppr * sizeof **angles);
        if (*angles == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        else if ((rc = gb_tape_estimate(times, count, ppr, *angles)) != GB_OK) {
            free(*angles);
            *angles = NULL;
        }
    }
    if (rc == GB_OK && ref != NULL) {
        /* numbered as `ref` (edge 0 is its stripe o): stripe 0 the same physical stripe */
        int o = 0;
        double *a = malloc((size_t)ppr * sizeof *a);
        if (a == NULL)
            rc = gb_error_set(GB_ENOMEM, "out of memory");
        else if ((rc = gb_tape_match(ref, ppr, times, count, &o)) == GB_OK) {
            const size_t P = (size_t)ppr, c = (P - (size_t)o) % P;
            for (size_t i = 0; i < P; i++)
                a[i] = (*angles)[(i + c) % P] - (*angles)[c] + (i + c >= P ? 2.0 * M_PI : 0.0);
            memcpy(*angles, a, P * sizeof *a);
        }
        free(a);
        if (rc != GB_OK) {
            free(*angles);
            *angles = NULL;
        }
    }
    if (rc == GB_OK && mean_rpm != NULL)
        *mean_rpm = count >= 2 && times[count - 1] > times[0]
                    ? 60.0 * (double)(count - 1) / (double)ppr / (times[count - 1] - times[0]) : NAN;
    if (rc != GB_OK)
        gb_error_prefix("tach channel '%s': ", ch->name);
    free(times);
    return rc;
}

/* the campaign's edge options (the bench's tachs) */
static int estimate_stripes(const gb_campaign *c, const gb_channel *ch, int ppr, gb_pulse_policy policy,
                            double **angles, double *mean_rpm)
{
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    eo.threshold = c->threshold;
    eo.hysteresis = c->hysteresis;
    eo.polarity = c->falling ? GB_EDGE_FALLING : GB_EDGE_RISING;
    return estimate_stripes_with(&eo, c->tolerance, ch, ppr, policy, NULL, angles, mean_rpm);
}

/* Both tapes' geometry from the calibration recording (docs/tach.md): the whole TE is
 * synchronous with the worm and, as gear order Z_g, with the gear too, so neither tape
 * may be corrected over the test itself. The gear tape is calibrated when the
 * recording carries the gear tach. */
static int calibrate_tape(const gb_campaign *c, gb_validation *v)
{
    gb_recording *rec = gb_recording_read(c->tape_calibration, NULL);
    if (rec == NULL) {
        char msg[768];
        snprintf(msg, sizeof msg, "%s", gb_error_message());
        return gb_error_set(gb_error_code(), "%s:%d: tape_calibration: %s", c->path,
                            c->tape_calibration_line, msg);
    }
    gb_channel ch;
    int rc = gb_recording_get(rec, c->tach_worm, &ch);
    if (rc != GB_OK) {
        char msg[768];
        snprintf(msg, sizeof msg, "%s", gb_error_message());
        gb_recording_destroy(rec);
        return gb_error_set(GB_ECONFIG, "%s:%d: tape_calibration '%s': %s", c->path,
                            c->tape_calibration_line, c->tape_calibration, msg);
    }
    int ppr = resolve_ppr(c->worm_ppr, &ch, c->params.worm_ppr);
    rc = estimate_stripes(c, &ch, ppr, c->pulses, &v->tape_angles, &v->calibration_rpm);
    if (rc == GB_OK) {
        v->tape_ppr = ppr;
        /* the run the model goes through too (docs/fit.md, "The TE through the
         * calibration"): its speed, length and load (unloaded unless it says otherwise) */
        v->calibration_duration_s = ch.sample_rate > 0.0 ? (double)ch.length / ch.sample_rate : NAN;
        double tq = 0.0;
        if (gb_recording_get_meta_number(rec, "torque_Nm", &tq) != GB_OK || !isfinite(tq))
            tq = 0.0;
        gb_error_clear();
        v->calibration_torque_Nm = tq;
    }
    if (rc == GB_OK) {
        if (gb_recording_get(rec, c->tach_gear, &ch) == GB_OK) {
            int gppr = resolve_ppr(c->gear_ppr, &ch, c->params.gear_ppr);
            int grc = estimate_stripes(c, &ch, gppr, c->pulses, &v->gear_tape_angles, NULL);
            if (grc == GB_OK) {
                v->gear_tape_ppr = gppr;
            } else if (grc == GB_EDATA) {
                /* e.g. fewer than two gear revolutions: the gear tape stays ideal, and the
                 * report says why */
                snprintf(v->gear_tape_note, sizeof v->gear_tape_note, "%s", gb_error_message());
                gb_error_clear();
            } else {
                rc = grc;
            }
        } else {
            snprintf(v->gear_tape_note, sizeof v->gear_tape_note,
                     "the calibration recording has no gear tach '%s'", c->tach_gear);
            gb_error_clear();
        }
    }
    gb_recording_destroy(rec);
    if (rc != GB_OK)
        return gb_error_prefix("%s:%d: tape_calibration '%s': ", c->path, c->tape_calibration_line,
                               c->tape_calibration);
    return GB_OK;
}

void gb_validation_destroy(gb_validation *v)
{
    if (v == NULL)
        return;
    for (size_t i = 0; i < v->n_tests; i++)
        test_result_free(&v->tests[i]);
    free(v->tests);
    gb_validate_series_free(v);
    gb_validate_runups_free(v);
    free(v->tape_angles);
    free(v->gear_tape_angles);
    gb_validate_model_tapes_free(&v->model_tapes);
    free(v);
}

/* What the processing of bench and model recordings shares. */
static void base_setup(const gb_validation *v, proc_setup *ps)
{
    const gb_campaign *c = v->campaign;
    *ps = (proc_setup){ .samples_per_rev = v->samples_per_rev, .mesh_order = v->mesh_order,
                        .policy = c->pulses, .geom = v->te_geometry,
                        .gear_tape_correction = c->gear_tape_correction,
                        .n_channels = c->n_pairs, .threshold = NAN, .hysteresis = 0.1,
                        .tolerance = 0.35, .campaign_path = c->path, .from_s = 0.0,
                        .to_s = INFINITY };
}

/* The numerical bench: ideal tapes with the model's ppr attributes. names[n_pairs]:
 * the model channels of [pairs]. */
static void model_setup(const gb_validation *v, const char **names, const gb_model_tapes *t, proc_setup *ps)
{
    base_setup(v, ps);
    ps->tach_worm = "tach_worm";
    ps->tach_gear = "tach_gear";
    ps->channels = names;
    ps->worm_ppr_fallback = v->campaign->params.worm_ppr;
    ps->gear_ppr_fallback = v->campaign->params.gear_ppr;
    /* through its own calibration run when the bench's tapes are calibrated (its pulses
     * then come through the bench's stripes, model_tachs) */
    if (t != NULL && t->worm_angles != NULL) {
        ps->tape_angles = t->worm_angles;
        ps->worm_ppr_fallback = t->worm_ppr;
    }
}

/* What must hold before any work: the inputs exist, the parameters are valid and build
 * a model (a bad surface file fails here), the angle grid holds the mesh order. */
static int check_run_inputs(const gb_campaign *c)
{
    if (gb_campaign_check_inputs(c) != GB_OK)
        return gb_error_code();
    if (gb_params_validate(&c->params) != GB_OK)
        return gb_error_prefix("%s: parameters '%s': ", c->path, c->params_path);
    /* build the model once here so that a bad surface file fails before any work */
    gb_model *probe = gb_model_create(&c->params);
    if (probe == NULL)
        return gb_error_prefix("%s: parameters '%s': ", c->path, c->params_path);
    gb_model_destroy(probe);
    const size_t S = c->samples_per_rev, mesh_order = (size_t)c->params.worm_starts;
    if (mesh_order >= S / 2)
        return gb_error_set(GB_ECONFIG, "%s: samples_per_rev %zu is too small for mesh order %zu",
                            c->path, S, mesh_order);
    return GB_OK;
}

/* Every test of the campaign, in parallel over opt->jobs threads (v->jobs); the
 * progress is the fraction of tests done and may cancel (GB_ECANCELLED). On failure the
 * error of the first failing test in campaign order, whatever the thread count. */
static int run_tests(const shared_setup *ss, const gb_validate_options *opt, gb_validation *v)
{
    const gb_campaign *c = ss->c;
    int status = GB_OK;
    int *codes = calloc(c->n_tests, sizeof *codes);
    char (*msgs)[1024] = calloc(c->n_tests, sizeof *msgs);
    if (codes == NULL || msgs == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto out;
    }
    int jobs = opt->jobs > 0 ? opt->jobs : omp_get_max_threads();
    if ((size_t)jobs > c->n_tests)
        jobs = (int)c->n_tests;
    if (jobs < 1)
        jobs = 1;
    v->jobs = jobs;
    double t_tests = gb_validate_now();
    const long n = (long)c->n_tests;
    int stop = 0;
    size_t done = 0;
    if (opt->progress != NULL && opt->progress(0.0, opt->progress_user) != 0) {
        status = gb_error_set(GB_ECANCELLED, "cancelled");
        goto out;
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(jobs)
    for (long i = 0; i < n; i++) {
        int skip;
#pragma omp atomic read
        skip = stop;
        if (skip)
            continue;
        int rc = run_test(ss, (size_t)i, &v->tests[i]);
        if (rc != GB_OK) {
            codes[i] = rc;
            snprintf(msgs[i], sizeof msgs[i], "%s", gb_error_message());
#pragma omp atomic write
            stop = 1;
        }
#pragma omp critical(gb_validate_progress)
        {
            done++;
            if (opt->progress != NULL && rc == GB_OK &&
                opt->progress((double)done / (double)n, opt->progress_user) != 0) {
                if (!codes[i]) {
                    codes[i] = GB_ECANCELLED;
                    snprintf(msgs[i], sizeof msgs[i], "cancelled");
                }
#pragma omp atomic write
                stop = 1;
            }
        }
    }
    v->seconds_tests = gb_validate_now() - t_tests;
    for (long i = 0; i < n; i++) {
        if (codes[i] != GB_OK) {
            /* the first failing test in campaign order, whatever the thread count */
            status = gb_error_set(codes[i], "%s", msgs[i]);
            break;
        }
    }
out:
    free(codes);
    free(msgs);
    return status;
}

/* The shaft angle of the bench's worm-tape stripe 0 in the model (docs/fit.md, "The TE
 * through the calibration"), from a test run with the model's tape at phase 0: the
 * bench TE's TSA starts at its stripe 0 and the model's at angle 0, so the model's TE
 * must turn by the tape's phase to match. Read on the phase of the mesh order k, where
 * the TE is largest and the tapes' residual small (it sits at the higher orders),
 * continuously; its 2 pi / k ambiguity resolved by check 1's whole-sample shift. */
static double tape_phase(const gb_test_result *tr, size_t S, size_t k)
{
    double er = 0.0, ei = 0.0, nr = 0.0, ni = 0.0;
    for (size_t j = 0; j < S; j++) {
        double w = 2.0 * M_PI * (double)((k * j) % S) / (double)S;
        er += tr->exp.te_tsa[j] * cos(w);
        ei -= tr->exp.te_tsa[j] * sin(w);
        nr += tr->num.te_tsa[j] * cos(w);
        ni -= tr->num.te_tsa[j] * sin(w);
    }
    double coarse = -tr->te.shift_deg * M_PI / 180.0, period = 2.0 * M_PI / (double)k;
    double phi = (atan2(ei, er) - atan2(ni, nr)) / (double)k;
    if (!isfinite(coarse))
        coarse = 0.0;
    phi += period * nearbyint((coarse - phi) / period);
    return phi;
}

gb_validation *gb_validate_run(const gb_campaign *c, const gb_validate_options *opt)
{
    if (c == NULL) {
        gb_error_set(GB_EINVAL, "validate: NULL campaign");
        return NULL;
    }
    gb_validate_options defaults;
    if (opt == NULL) {
        gb_validate_options_init(&defaults);
        opt = &defaults;
    }
    double t_start = gb_validate_now();
    if (check_run_inputs(c) != GB_OK)
        return NULL;
    const gb_params *pp = &c->params;
    const size_t S = c->samples_per_rev, mesh_order = (size_t)pp->worm_starts;

    gb_validation *v = calloc(1, sizeof *v);
    shared_setup ss;
    memset(&ss, 0, sizeof ss);
    const char **model_names = NULL;
    if (v == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    v->campaign = c;
    v->samples_per_rev = S;
    v->mesh_order = mesh_order;
    v->te_geometry = (gb_te_geometry){ .pressure_angle_rad = pp->pressure_angle_rad,
                                       .lead_angle_rad = NAN,
                                       .worm_radius_m = pp->worm_radius_m,
                                       .gear_radius_m = pp->gear_radius_m,
                                       .worm_starts = pp->worm_starts,
                                       .gear_teeth = pp->gear_teeth };
    if (c->tape_calibration != NULL && (calibrate_tape(c, v) != GB_OK ||
                                        gb_validate_model_tapes(v, &c->params, &v->model_tapes) != GB_OK))
        goto fail;

    ss.c = c;
    ss.v = v;
    ss.n_read = 2 + c->n_pairs;
    ss.read_names = malloc(ss.n_read * sizeof *ss.read_names);
    model_names = malloc(c->n_pairs * sizeof *model_names);
    v->tests = calloc(c->n_tests, sizeof *v->tests);
    if (ss.read_names == NULL || model_names == NULL || v->tests == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    v->n_tests = c->n_tests;
    ss.read_names[0] = c->tach_worm;
    ss.read_names[1] = c->tach_gear;
    for (size_t k = 0; k < c->n_pairs; k++) {
        ss.read_names[2 + k] = c->pairs[k].bench;
        model_names[k] = c->pairs[k].model;
    }
    proc_setup base;
    base_setup(v, &base);
    ss.bench = base;
    ss.bench.tach_worm = c->tach_worm;
    ss.bench.tach_gear = c->tach_gear;
    ss.bench.channels = ss.read_names + 2;
    ss.bench.worm_ppr = c->worm_ppr;
    ss.bench.gear_ppr = c->gear_ppr;
    ss.bench.worm_ppr_fallback = v->tape_angles ? v->tape_ppr : pp->worm_ppr;
    ss.bench.gear_ppr_fallback = v->gear_tape_angles ? v->gear_tape_ppr : pp->gear_ppr;
    ss.bench.tape_angles = v->tape_angles;
    /* the campaign's tach options are for the bench's tachs; the simulation's are ideal */
    ss.bench.threshold = c->threshold;
    ss.bench.hysteresis = c->hysteresis;
    ss.bench.tolerance = c->tolerance;
    ss.bench.falling = c->falling;
    ss.bench.ppr_override = c->ppr_override;
    ss.bench.worm_ppr_line = c->worm_ppr_line;
    ss.bench.gear_ppr_line = c->gear_ppr_line;
    ss.bench.gear_tape_angles = v->gear_tape_angles;
    model_setup(v, model_names, &v->model_tapes, &ss.model);
    /* where the bench's worm tape sits on the shaft (docs/fit.md, "The TE through the
     * calibration"): the model through the calibrated tape at phase 0 against the bench
     * at the test nearest the calibration speed, where the tape's residual is smallest;
     * check 1's shift of the TE is the tape's phase */
    if (v->model_tapes.worm_angles != NULL && c->n_tests > 0) {
        size_t best = 0;
        for (size_t i = 1; i < c->n_tests; i++)
            if (fabs(c->tests[i].worm_speed_rpm - v->calibration_rpm) <
                fabs(c->tests[best].worm_speed_rpm - v->calibration_rpm))
                best = i;
        gb_test_result tr;
        memset(&tr, 0, sizeof tr);
        int rc = run_test(&ss, best, &tr);
        if (rc == GB_OK)
            v->model_tape_phase = tape_phase(&tr, S, mesh_order);
        test_result_free(&tr);
        if (rc != GB_OK)
            goto fail;
        v->model_tape_test = best;
        gb_validate_model_tapes_free(&v->model_tapes);
        if (gb_validate_model_tapes(v, &c->params, &v->model_tapes) != GB_OK)
            goto fail;
        model_setup(v, model_names, &v->model_tapes, &ss.model);
    }

    v->seconds_setup = gb_validate_now() - t_start;
    if (run_tests(&ss, opt, v) != GB_OK)
        goto fail;
    /* check 3: the run-up tests, after the steady ones (whose results they leave alone) */
    if (gb_validate_runups(v, opt->jobs) != GB_OK)
        goto fail;
    double t_checks = gb_validate_now();
    if (gb_validate_series(v) != GB_OK || gb_validate_findings(v) != GB_OK)
        goto fail;
    gb_validate_count_checks(v);
    v->seconds_checks = gb_validate_now() - t_checks;
    free(ss.read_names);
    free(model_names);
    return v;
fail:
    free(ss.read_names);
    free(model_names);
    gb_validation_destroy(v);
    return NULL;
}

/* ---- for the calibration (fit.c, docs/fit.md) ------------------------------------------ */

void gb_validate_run_result_free(gb_run_result *r)
{
    if (r != NULL)
        run_result_free(r);
}

int gb_validate_model_test(const gb_validation *v, const gb_params *base, const gb_model_tapes *tapes,
                           size_t i, gb_run_result *out)
{
    const gb_campaign *c = v->campaign;
    memset(out, 0, sizeof *out);
    if (i >= c->n_tests)
        return gb_error_set(GB_EINVAL, "validate: test %zu of %zu", i, c->n_tests);
    const gb_campaign_test *t = &c->tests[i];
    const char **names = malloc((c->n_pairs ? c->n_pairs : 1) * sizeof *names);
    if (names == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t k = 0; k < c->n_pairs; k++)
        names[k] = c->pairs[k].model;
    proc_setup ps;
    model_setup(v, names, tapes, &ps);
    gb_params p;
    test_params(c, t, base, &p);
    gb_recording *sim = NULL;
    int rc = gb_contributions_simulate(&p, &sim, NULL, NULL);
    if (rc != GB_OK) {
        gb_error_prefix("test '%s': simulation at %g rpm, %g N m: ", t->name, t->worm_speed_rpm,
                        t->gear_torque_Nm);
    } else {
        rc = housing_zero_mean(c, sim);
        if (rc == GB_OK)
            rc = model_tachs(v, tapes, sim);
        if (rc == GB_OK)
            rc = process_recording(sim, &ps, out);
        if (rc == GB_OK && c->housing_section_line != 0 && i < v->n_tests && v->tests[i].pairs != NULL) {
            /* through the FRFs, over the orders the validation compared */
            double rates[64], *r = c->n_pairs <= 64 ? rates : malloc(c->n_pairs * sizeof *r);
            if (r == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
            } else {
                for (size_t k = 0; k < c->n_pairs; k++)
                    r[k] = v->tests[i].pairs[k].bench_rate_Hz;
                rc = gb_validate_housing_apply(c, t, &v->tests[i].exp, r, out);
                if (r != rates)
                    free(r);
            }
        }
        if (rc != GB_OK) {
            run_result_free(out);
            gb_error_prefix("test '%s': simulated recording: ", t->name);
        }
    }
    gb_recording_destroy(sim);
    free(names);
    return rc;
}

int gb_validate_bench_noise(const gb_validation *v, size_t i, double *noise, double *te_order_noise)
{
    const gb_campaign *c = v->campaign;
    if (i >= c->n_tests)
        return gb_error_set(GB_EINVAL, "validate: test %zu of %zu", i, c->n_tests);
    const gb_campaign_test *t = &c->tests[i];
    size_t n_read = 2 + c->n_pairs;
    const char **names = malloc(n_read * sizeof *names);
    if (names == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    names[0] = c->tach_worm;
    names[1] = c->tach_gear;
    for (size_t k = 0; k < c->n_pairs; k++)
        names[2 + k] = c->pairs[k].bench;
    /* the bench's processing exactly as gb_validate_run sets it up */
    proc_setup ps;
    base_setup(v, &ps);
    ps.tach_worm = c->tach_worm;
    ps.tach_gear = c->tach_gear;
    ps.channels = names + 2;
    ps.worm_ppr = c->worm_ppr;
    ps.gear_ppr = c->gear_ppr;
    ps.worm_ppr_fallback = v->tape_angles ? v->tape_ppr : c->params.worm_ppr;
    ps.gear_ppr_fallback = v->gear_tape_angles ? v->gear_tape_ppr : c->params.gear_ppr;
    ps.tape_angles = v->tape_angles;
    ps.gear_tape_angles = v->gear_tape_angles;
    ps.threshold = c->threshold;
    ps.hysteresis = c->hysteresis;
    ps.tolerance = c->tolerance;
    ps.falling = c->falling;
    ps.ppr_override = c->ppr_override;
    ps.worm_ppr_line = c->worm_ppr_line;
    ps.gear_ppr_line = c->gear_ppr_line;
    ps.from_s = t->from_s;
    ps.to_s = t->to_s;
    ps.noise = noise;
    ps.te_order_noise = te_order_noise;
    gb_read_options ro = { .format = GB_FORMAT_AUTO, .channels = names, .n_channels = n_read };
    gb_recording *bench = gb_recording_read(t->recording, &ro);
    int rc;
    if (bench == NULL) {
        rc = gb_error_prefix("%s:%d: test '%s': ", c->path, t->recording_line, t->name);
    } else {
        gb_run_result r;
        rc = process_recording(bench, &ps, &r);
        run_result_free(&r);
        if (rc != GB_OK)
            gb_error_prefix("test '%s': bench recording '%s': ", t->name, t->recording);
    }
    gb_recording_destroy(bench);
    free(names);
    return rc;
}
