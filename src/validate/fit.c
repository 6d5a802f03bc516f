/* Calibrating the model to a campaign (docs/fit.md): weighted nonlinear least squares
 * over bounded, transformed parameters with GSL's trust-region Levenberg-Marquardt and
 * geodesic acceleration; the residuals are what the validation's checks compare (the TE
 * TSAs in metres, the channels' TSA shapes, the check-2 index trends), each divided by
 * the bench's measured noise; the Jacobian by forward differences whose columns and
 * tests run in parallel (OpenMP, every task writes its own slot: thread-count
 * independent); standard errors and identifiability from the SVD of the scaled
 * Jacobian at the solution. */
#include "gearbench/fit.h"
#include "gearbench/error.h"
#include "validate_internal.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void gb_fit_options_init(gb_fit_options *opt)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    opt->max_iter = 25;
    opt->xtol = 1e-6;
    opt->gtol = 1e-8;
    opt->ftol = 1e-10;
    opt->fd_step = 1e-3;
    opt->use_te = opt->use_shapes = opt->use_trends = 1;
    opt->max_order = GB_RESULTS_MAX_ORDER;
    opt->line_Hz = NAN;   /* the campaign's line_frequency_hz */
    opt->periodic = 1;
}

int gb_fit_free_parse(const char *spec, gb_fit_free *out)
{
    if (spec == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "fit: NULL free-parameter spec");
    memset(out, 0, sizeof *out);
    out->lo = out->hi = NAN;
    const char *eq = strchr(spec, '=');
    size_t klen = eq ? (size_t)(eq - spec) : strlen(spec);
    if (klen == 0 || klen >= sizeof out->key)
        return gb_error_set(GB_EINVAL, "--free '%s': expected KEY or KEY=LO:HI (e.g. "
                            "inertia.worm_mass_kg=0.5:1.5)", spec);
    memcpy(out->key, spec, klen);
    out->key[klen] = '\0';
    if (eq == NULL)
        return GB_OK;
    char *end;
    double lo = strtod(eq + 1, &end);
    if (end == eq + 1 || *end != ':')
        return gb_error_set(GB_EINVAL, "--free '%s': expected KEY=LO:HI, LO a number", spec);
    const char *h = end + 1;
    double hi = strtod(h, &end);
    if (end == h || *end != '\0')
        return gb_error_set(GB_EINVAL, "--free '%s': expected KEY=LO:HI, HI a number", spec);
    if (!isfinite(lo) || !isfinite(hi))
        return gb_error_set(GB_EINVAL, "--free '%s': the bounds must be finite", spec);
    if (!(lo < hi))
        return gb_error_set(GB_EINVAL, "--free '%s': LO %g must be below HI %g", spec, lo, hi);
    out->lo = lo;
    out->hi = hi;
    return GB_OK;
}

/* ---- the transform: z (unbounded, what GSL moves) <-> x (file units, in (lo, hi)) ---- */
static double logistic(double z)
{
    return z >= 0.0 ? 1.0 / (1.0 + exp(-z)) : exp(z) / (1.0 + exp(z));
}

static double z_to_x(const gb_fit_param *p, double z)
{
    double s = logistic(z);
    if (p->log_scale)
        return exp(log(p->lo) + (log(p->hi) - log(p->lo)) * s);
    return p->lo + (p->hi - p->lo) * s;
}

static double x_to_z(const gb_fit_param *p, double x)
{
    double u = p->log_scale ? (log(x) - log(p->lo)) / (log(p->hi) - log(p->lo))
                            : (x - p->lo) / (p->hi - p->lo);
    return log(u / (1.0 - u));
}

/* ---- the problem ------------------------------------------------------------------------ */
typedef struct fit_ctx {
    const gb_campaign *c;
    gb_validation *v0;          /* the start's validation: bench TSAs, alignments, series */
    const gb_fit_options *opt;
    size_t P, nt, np, S;
    gb_fit_param *par;
    int jobs;
    /* the bench, per test i (and pair k: index i * np + k) */
    size_t K;                   /* orders 1..K = S/2 - 1 in the residuals */
    double *cos_t, *sin_t;      /* [S] cos and sin of 2 pi m / S */
    double *te_exp;             /* [nt 2K] the bench TE's orders (re, im), m */
    double *te_sigma;           /* [nt K] the TE's weight per order k = 1..K: the standard error
                                   of its real and imaginary parts (unnormalised DFT), m */
    double *ch_exp;             /* [nt np 2K] the orders of the unit-rms bench shapes */
    double *ch_sigma;           /* [nt np] of the unit-rms shape */
    double *ch_index_sigma;     /* [nt np] of the index / the series maximum is applied later */
    double *raw_noise;          /* [nt (1 + np)] measured, before the floor */
    double *te_order_noise;     /* [nt (S/2 - 1)] the TE's per order, measured, before the floor */
    unsigned char *line_skip;   /* [nt K] 1: order k of test i lies on a line harmonic
                                   (opt->line_Hz), left out of the shapes; NULL: none */
    size_t n_line_skip;         /* how many (test, order) pairs */
    size_t n_res, off_shape, off_trend;
    /* evaluations */
    gb_fit_eval *evals;
    size_t n_evals, cap_evals;
    double *cache_z, *cache_f;  /* the last F evaluation (GSL asks df at the point it had f) */
    int cache_valid;
} fit_ctx;

/* X_k = sum_j x_j e^{-2 pi i j k / S}, k = 1..K, into out[2K] as (re, im) */
static void dft(const fit_ctx *cx, const double *x, double *out)
{
    gb_validate_dft_orders(x, cx->S, cx->K, cx->cos_t, cx->sin_t, out);
}

/* The circular shift tau (samples, continuous) of the model's `num` that maximises its
 * cross-correlation with `exp` (both as orders, [2K]): C(tau) = sum_k Re(E_k conj(N_k)
 * e^{i w_k tau}), w_k = 2 pi k / S; the best whole sample first, then gb_shift_refine
 * (Newton on C' = 0), the rule check 1's gb_shape_compare uses, so that the objective is
 * smooth in the parameters (docs/fit.md, "Alignment"). cross[2K]: scratch. */
static double best_shift(const fit_ctx *cx, const double *e, const double *n, double *cross)
{
    const size_t S = cx->S, K = cx->K;
    for (size_t k = 1; k <= K; k++) {
        cross[2 * (k - 1)] = e[2 * (k - 1)] * n[2 * (k - 1)] + e[2 * (k - 1) + 1] * n[2 * (k - 1) + 1];
        cross[2 * (k - 1) + 1] = e[2 * (k - 1) + 1] * n[2 * (k - 1)] - e[2 * (k - 1)] * n[2 * (k - 1) + 1];
    }
    size_t best = 0;
    double cbest = -INFINITY;
    for (size_t t = 0; t < S; t++) {
        double c = 0.0;
        size_t m = 0;
        for (size_t k = 1; k <= K; k++) {
            m += t;
            if (m >= S)
                m %= S;
            c += cross[2 * (k - 1)] * cx->cos_t[m] - cross[2 * (k - 1) + 1] * cx->sin_t[m];
        }
        if (c > cbest) {
            cbest = c;
            best = t;
        }
    }
    return gb_shift_refine(cross, K, S, (double)best);
}

/* out[2K] = sqrt(2/S) (E_k - scale N_k e^{-i w_k tau}) / sigma: by Parseval the same sum
 * of squares as the S samples of the difference of the two zero-mean TSAs, the model's
 * shifted by tau. With sig_k[K] (not NULL) order k is divided by sig_k[k - 1] instead:
 * the standard error of its real and imaginary parts (a white noise whose TSA sample
 * has the standard error sigma gives sigma sqrt(S/2) at every order). */
static void order_residuals(const fit_ctx *cx, const double *e, const double *n, double tau,
                            double scale, double sigma, const double *sig_k, double *out)
{
    const size_t S = cx->S;
    const double g0 = sqrt(2.0 / (double)S) / sigma;
    for (size_t k = 1; k <= cx->K; k++) {
        double w = 2.0 * M_PI * (double)k / (double)S, cs = cos(w * tau), sn = sin(w * tau);
        double nr = n[2 * (k - 1)], ni = n[2 * (k - 1) + 1];
        double ar = scale * (nr * cs + ni * sn), ai = scale * (ni * cs - nr * sn);
        double g = sig_k != NULL ? 1.0 / sig_k[k - 1] : g0;
        out[2 * (k - 1)] = g * (e[2 * (k - 1)] - ar);
        out[2 * (k - 1) + 1] = g * (e[2 * (k - 1) + 1] - ai);
    }
}

/* rms of a zero-mean signal from its orders 1..K */
static double orders_rms(const fit_ctx *cx, const double *x)
{
    double ss = 0.0;
    for (size_t j = 0; j < 2 * cx->K; j++)
        ss += x[j] * x[j];
    return sqrt(2.0 * ss) / (double)cx->S;
}

/* the orders of test i a line pick-up holds set to 0 in x[2K] (docs/fit.md) */
static void skip_line_orders(const fit_ctx *cx, size_t i, double *x)
{
    if (cx->line_skip == NULL)
        return;
    const unsigned char *m = cx->line_skip + i * cx->K;
    for (size_t k = 1; k <= cx->K; k++)
        if (m[k - 1])
            x[2 * (k - 1)] = x[2 * (k - 1) + 1] = 0.0;
}

/* which orders of each test fall on a harmonic of opt->line_Hz: the rule check 1 uses
 * (gb_validate_line_orders: |k f_w - m line| < f_w / R, the width of an order over the R
 * revolutions the TSA averages) */
static int line_orders(fit_ctx *cx)
{
    const double line = isnan(cx->opt->line_Hz) ? cx->c->line_frequency_hz : cx->opt->line_Hz;
    if (!(line > 0.0))
        return GB_OK;
    cx->line_skip = calloc(cx->nt * cx->K, 1);
    if (cx->line_skip == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t i = 0; i < cx->nt; i++) {
        const gb_chain_result *ch = cx->v0->tests[i].exp.chain;
        cx->n_line_skip += gb_validate_line_orders(line, ch->mean_rpm, ch->revolutions, cx->K,
                                                   cx->line_skip + i * cx->K);
    }
    return GB_OK;
}

/* the residual blocks of one test from its model run; idx[np] its indices; tmp[4K] */
static void test_block(const fit_ctx *cx, size_t i, const gb_run_result *run, double *te_block,
                       double *shape_block, double *idx, double *tmp)
{
    const size_t np = cx->np, B = 2 * cx->K;
    if (te_block != NULL) {
        const double *e = cx->te_exp + i * B;
        dft(cx, run->te_tsa, tmp);
        order_residuals(cx, e, tmp, best_shift(cx, e, tmp, tmp + B), 1.0, 1.0, cx->te_sigma + i * cx->K,
                        te_block);
    }
    for (size_t k = 0; k < np; k++) {
        const gb_chain_channel *cn = &run->chain->channels[k];
        idx[k] = cn->index;
        if (shape_block == NULL)
            continue;
        double *out = shape_block + k * B;
        const double *e = cx->ch_exp + (i * np + k) * B;
        double sig = cx->ch_sigma[i * np + k];
        dft(cx, cn->tsa, tmp);
        skip_line_orders(cx, i, tmp);
        double rms = orders_rms(cx, tmp);
        if (!(rms > 0.0) || !isfinite(sig)) {
            memset(out, 0, B * sizeof *out);
            continue;
        }
        order_residuals(cx, e, tmp, best_shift(cx, e, tmp, tmp + B), 1.0 / rms, sig, NULL, out);
    }
}

/* the check-2 residuals from every test's indices idx[nt np] */
static void trend_block(const fit_ctx *cx, const double *idx, double *out)
{
    const gb_validation *v = cx->v0;
    size_t o = 0;
    for (size_t s = 0; s < v->n_series; s++) {
        const gb_series_result *sr = &v->series[s];
        for (size_t k = 0; k < cx->np; k++) {
            double emax = 0.0, nmax = 0.0;
            for (size_t q = 0; q < sr->n; q++) {
                emax = fmax(emax, sr->pairs[k].exp[q]);
                nmax = fmax(nmax, idx[sr->tests[q] * cx->np + k]);
            }
            for (size_t q = 0; q < sr->n; q++) {
                size_t t = sr->tests[q];
                double en = emax > 0.0 ? sr->pairs[k].exp[q] / emax : 0.0;
                double nn = nmax > 0.0 ? idx[t * cx->np + k] / nmax : 0.0;
                double sig = emax > 0.0 ? cx->ch_index_sigma[t * cx->np + k] / emax : NAN;
                out[o++] = isfinite(sig) && sig > 0.0 ? (nn - en) / sig : 0.0;
            }
        }
    }
}

static size_t trend_count(const fit_ctx *cx)
{
    size_t n = 0;
    for (size_t s = 0; s < cx->v0->n_series; s++)
        n += cx->v0->series[s].n * cx->np;
    return n;
}

/* file-unit values x[P] onto the campaign's parameters */
static int apply(const fit_ctx *cx, const double *x, gb_params *p)
{
    *p = cx->c->params;
    for (size_t k = 0; k < cx->P; k++) {
        char buf[160];
        snprintf(buf, sizeof buf, "%s=%.17g", cx->par[k].key, x[k]);
        if (gb_params_set(p, buf) != GB_OK)
            return gb_error_code();
    }
    if (gb_params_validate(p) != GB_OK)
        return gb_error_code();
    p->periodic_record = cx->opt->periodic;   /* an evaluation's simulations (docs/fit.md) */
    return GB_OK;
}

static int log_eval(fit_ctx *cx, gb_fit_eval_kind kind, int param, double chi2, double seconds)
{
    if (cx->n_evals == cx->cap_evals) {
        size_t cap = cx->cap_evals ? 2 * cx->cap_evals : 64;
        gb_fit_eval *e = realloc(cx->evals, cap * sizeof *e);
        if (e == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        cx->evals = e;
        cx->cap_evals = cap;
    }
    cx->evals[cx->n_evals++] = (gb_fit_eval){ .kind = kind, .param = param, .chi2 = chi2,
                                              .seconds = seconds };
    return GB_OK;
}

/* One (evaluation, test) task's outcome, as a slot the distributor gathers
 * (gearbench/distribute.h): this header, then the doubles of the test's TE residuals
 * [2K] (use_te), its shape residuals [np 2K] (use_shapes) and its channels' indices [np]. */
typedef struct task_head {
    double seconds;
    int code;
    char message[1020];
} task_head;

static size_t task_doubles(const fit_ctx *cx)
{
    return (cx->opt->use_te ? 2 * cx->K : 0) + (cx->opt->use_shapes ? cx->np * 2 * cx->K : 0) + cx->np;
}

/* Task q = c nt + i into its slot, on the calling thread; tmp[2S]. */
static void run_task(const fit_ctx *cx, const gb_params *ps, const gb_model_tapes *tapes, size_t q,
                     unsigned char *slot, double *tmp)
{
    const size_t nt = cx->nt, np = cx->np, B = 2 * cx->K;
    const size_t c = q / nt, i = q % nt;
    task_head *h = (task_head *)slot;
    double *d = (double *)(slot + sizeof *h);
    double *te = cx->opt->use_te ? d : NULL;
    double *shape = cx->opt->use_shapes ? d + (te ? B : 0) : NULL;
    double *idx = d + (te ? B : 0) + (shape ? np * B : 0);
    if (tmp == NULL) {
        h->code = GB_ENOMEM;
        snprintf(h->message, sizeof h->message, "out of memory");
        return;
    }
    double t0 = gb_validate_now();
    gb_run_result run;
    int rc = gb_validate_model_test(cx->v0, &ps[c], &tapes[c], i, &run);
    if (rc != GB_OK) {
        h->code = rc;
        snprintf(h->message, sizeof h->message, "%s", gb_error_message());
        return;
    }
    test_block(cx, i, &run, te, shape, idx, tmp);
    gb_validate_run_result_free(&run);
    h->code = GB_OK;
    h->seconds = gb_validate_now() - t0;
}

/* The tapes of every trial point's model (gb_validate_model_tapes: one simulation of
 * the calibration run each, over the threads); all zero without a tape calibration. */
static int model_tapes(const fit_ctx *cx, const gb_params *ps, size_t nc, gb_model_tapes *tapes)
{
    if (cx->v0->tape_angles == NULL)
        return GB_OK;
    int *codes = calloc(nc, sizeof *codes);
    char (*msgs)[1024] = calloc(nc, sizeof *msgs);
    if (codes == NULL || msgs == NULL) {
        free(codes);
        free(msgs);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(cx->jobs)
    for (long c = 0; c < (long)nc; c++)
        if ((codes[c] = gb_validate_model_tapes(cx->v0, &ps[c], &tapes[c])) != GB_OK)
            snprintf(msgs[c], sizeof msgs[c], "%s", gb_error_message());
    int status = GB_OK;
    for (size_t c = 0; c < nc; c++)
        if (codes[c] != GB_OK) {
            status = gb_error_set(codes[c], "%s", msgs[c]);
            break;
        }
    free(codes);
    free(msgs);
    return status;
}

/* nc evaluations at once: xs[nc P] file units -> f[nc n_res]. Every (evaluation, test)
 * pair is one task writing its own slot; the tasks are split in blocks over the ranks
 * (docs/mpi.md), each rank's block over its OpenMP threads, and the slots gathered to
 * every rank in task order: the same numbers on any rank and thread count. */
static int eval_many(fit_ctx *cx, const double *xs, size_t nc, double *f, gb_fit_eval_kind kind,
                     const int *param)
{
    const size_t nt = cx->nt, np = cx->np, S = cx->S, n = cx->n_res, B = 2 * cx->K;
    const gb_fit_options *o = cx->opt;
    const gb_distributor *d = o->distributor != NULL ? o->distributor : gb_distributor_serial();
    const size_t tasks = nc * nt, slot = sizeof(task_head) + task_doubles(cx) * sizeof(double);
    int status = GB_OK;
    gb_params *ps = malloc(nc * sizeof *ps);
    gb_model_tapes *tapes = calloc(nc, sizeof *tapes);
    double *idx = calloc(nc * nt * (np ? np : 1), sizeof *idx);
    double *secs = calloc(nc * nt, sizeof *secs);
    unsigned char *slots = calloc(tasks, slot);
    size_t *counts = malloc((size_t)d->size * sizeof *counts), first = 0;
    if (ps == NULL || tapes == NULL || idx == NULL || secs == NULL || slots == NULL || counts == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        if (d->size > 1)   /* this rank alone: the others would wait in the gather */
            d->abort(d->ctx, gb_exit_code(GB_ENOMEM));
        goto out;
    }
    /* the same trial points on every rank: a refusal here is every rank's */
    for (size_t c = 0; c < nc; c++)
        if ((status = apply(cx, xs + c * cx->P, &ps[c])) != GB_OK)
            goto out;
    /* each trial point's model through the campaign's tape calibration (docs/fit.md,
     * "The TE through the calibration"), on every rank alike */
    if ((status = model_tapes(cx, ps, nc, tapes)) != GB_OK)
        goto out;
    gb_distributor_blocks(d, tasks, counts, &first);
    const long mine = (long)counts[d->rank];
#pragma omp parallel num_threads(cx->jobs)
    {
        double *tmp = malloc(2 * S * sizeof *tmp);   /* 4K < 2S: orders and their cross spectrum */
#pragma omp for schedule(dynamic, 1)
        for (long j = 0; j < mine; j++) {
            size_t q = first + (size_t)j;
            run_task(cx, ps, tapes, q, slots + q * slot, tmp);
        }
        free(tmp);
    }
    if ((status = d->allgather(d->ctx, slots, slot, counts)) != GB_OK)
        goto out;
    for (size_t q = 0; q < tasks; q++) {
        const task_head *h = (const task_head *)(slots + q * slot);
        if (h->code != GB_OK) {
            status = gb_error_set(h->code, "%s", h->message);
            goto out;
        }
        const double *dd = (const double *)(slots + q * slot + sizeof *h);
        const size_t c = q / nt, i = q % nt;
        double *fc = f + c * n;
        if (o->use_te) {
            memcpy(fc + i * B, dd, B * sizeof *dd);
            dd += B;
        }
        if (o->use_shapes) {
            memcpy(fc + cx->off_shape + i * np * B, dd, np * B * sizeof *dd);
            dd += np * B;
        }
        memcpy(idx + q * np, dd, np * sizeof *dd);
        secs[q] = h->seconds;
    }
    for (size_t c = 0; c < nc; c++) {
        double *fc = f + c * n;
        if (o->use_trends)
            trend_block(cx, idx + c * nt * np, fc + cx->off_trend);
        double chi2 = 0.0, sec = 0.0;
        for (size_t j = 0; j < n; j++)
            chi2 += fc[j] * fc[j];
        for (size_t i = 0; i < nt; i++)
            sec += secs[c * nt + i];
        if ((status = log_eval(cx, kind, param ? param[c] : -1, chi2, sec)) != GB_OK)
            goto out;
    }
out:
    for (size_t c = 0; tapes != NULL && c < nc; c++)
        gb_validate_model_tapes_free(&tapes[c]);
    free(tapes);
    free(ps);
    free(idx);
    free(secs);
    free(slots);
    free(counts);
    return status;
}

/* ---- the GSL callbacks (z coordinates) ------------------------------------------------- */
static int cb_f(const gsl_vector *z, void *user, gsl_vector *f)
{
    fit_ctx *cx = user;
    double x[GB_FIT_MAX_PARAMS] = {0};
    for (size_t k = 0; k < cx->P; k++) {
        x[k] = z_to_x(&cx->par[k], gsl_vector_get(z, k));
        if (!isfinite(x[k]))
            return GSL_EDOM;   /* a step the solver rejects */
    }
    if (eval_many(cx, x, 1, cx->cache_f, GB_FIT_EVAL_F, NULL) != GB_OK) {
        cx->cache_valid = 0;
        return GSL_EFAILED;
    }
    for (size_t k = 0; k < cx->P; k++)
        cx->cache_z[k] = gsl_vector_get(z, k);
    cx->cache_valid = 1;
    for (size_t j = 0; j < cx->n_res; j++)
        gsl_vector_set(f, j, cx->cache_f[j]);
    return GSL_SUCCESS;
}

static int cb_df(const gsl_vector *z, void *user, gsl_matrix *J)
{
    fit_ctx *cx = user;
    const size_t P = cx->P, n = cx->n_res;
    int same = cx->cache_valid;
    for (size_t k = 0; k < P && same; k++)
        same = cx->cache_z[k] == gsl_vector_get(z, k);
    if (!same) {
        double x0[GB_FIT_MAX_PARAMS] = {0};
        for (size_t k = 0; k < P; k++)
            x0[k] = z_to_x(&cx->par[k], gsl_vector_get(z, k));
        if (eval_many(cx, x0, 1, cx->cache_f, GB_FIT_EVAL_F, NULL) != GB_OK)
            return GSL_EFAILED;
        for (size_t k = 0; k < P; k++)
            cx->cache_z[k] = gsl_vector_get(z, k);
        cx->cache_valid = 1;
    }
    const double h = cx->opt->fd_step;
    double *xs = calloc(P * P, sizeof *xs), *fs = calloc(P * n, sizeof *fs);
    int *which = calloc(P, sizeof *which);
    int rc = GSL_SUCCESS;
    if (xs == NULL || fs == NULL || which == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        rc = GSL_ENOMEM;
        goto out;
    }
    for (size_t c = 0; c < P; c++) {
        which[c] = (int)c;
        for (size_t k = 0; k < P; k++)
            xs[c * P + k] = z_to_x(&cx->par[k], gsl_vector_get(z, k) + (k == c ? h : 0.0));
    }
    if (eval_many(cx, xs, P, fs, GB_FIT_EVAL_JACOBIAN, which) != GB_OK) {
        rc = GSL_EFAILED;
        goto out;
    }
    for (size_t c = 0; c < P; c++)
        for (size_t j = 0; j < n; j++)
            gsl_matrix_set(J, j, c, (fs[c * n + j] - cx->cache_f[j]) / h);
out:
    free(xs);
    free(fs);
    free(which);
    return rc;
}

/* ---- set-up ------------------------------------------------------------------------------ */
static int setup_params(const gb_campaign *c, const gb_fit_free *fr, size_t n, gb_fit_param *par)
{
    for (size_t k = 0; k < n; k++) {
        gb_fit_param *p = &par[k];
        memset(p, 0, sizeof *p);
        snprintf(p->key, sizeof p->key, "%s", fr[k].key);
        for (size_t j = 0; j < k; j++)
            if (strcmp(par[j].key, p->key) == 0)
                return gb_error_set(GB_EINVAL, "--free %s is given twice", p->key);
        double rlo, rhi;
        const char *unit = "";
        int rc = gb_params_range(p->key, &rlo, &rhi, &unit);
        if (rc == GB_EINVAL)
            return gb_error_set(GB_EINVAL, "--free %s: not a numeric parameter (a choice or a "
                                "path cannot be fitted)", p->key);
        if (rc != GB_OK)
            return gb_error_set(GB_EINVAL, "--free %s: unknown parameter (the keys are those of the "
                                "parameter file, section.key: docs/model.md)", p->key);
        p->unit = unit;
        char buf[128];
        if (gb_params_format(&c->params, p->key, buf, sizeof buf) != GB_OK)
            return gb_error_prefix("--free %s: ", p->key);
        char *end;
        double x0 = strtod(buf, &end);
        if (buf[0] == '\0' || *end != '\0' || !isfinite(x0)) {
            /* an absent optional key (a per-direction bearing stiffness) starts from
             * what the model uses in its place */
            if (strncmp(p->key, "stiffness.bearing_", 18) == 0) {
                x0 = c->params.bearing_N_per_m;
            } else {
                return gb_error_set(GB_EINVAL, "--free %s: the parameter file gives it no value "
                                    "to start from: set it (--set %s=VALUE)", p->key, p->key);
            }
        }
        p->start = x0;
        if (isnan(fr[k].lo)) {
            if (!(x0 > 0.0))
                return gb_error_set(GB_EINVAL, "--free %s: its start %g is not positive, so it "
                                    "has no default bounds: give them (--free %s=LO:HI)", p->key, x0,
                                    p->key);
            p->lo = fmax(x0 / 10.0, rlo);
            p->hi = fmin(x0 * 10.0, rhi);
        } else {
            p->lo = fr[k].lo;
            p->hi = fr[k].hi;
        }
        if (!(p->lo < p->hi))
            return gb_error_set(GB_EINVAL, "--free %s: LO %g must be below HI %g", p->key, p->lo, p->hi);
        if (p->lo < rlo || p->hi > rhi)
            return gb_error_set(GB_EINVAL, "--free %s=%g:%g: the bounds must lie within the key's "
                                "physical range [%g, %g] %s", p->key, p->lo, p->hi, rlo, rhi, unit);
        if (!(x0 > p->lo && x0 < p->hi))
            return gb_error_set(GB_EINVAL, "--free %s: the start %g (from the parameter file) is "
                                "not inside its bounds (%g, %g): widen them or set the start "
                                "(--set %s=VALUE)", p->key, x0, p->lo, p->hi, p->key);
        p->log_scale = p->lo > 0.0;
    }
    return GB_OK;
}

/* the bench: zero-mean TSAs, shapes, and the noise of each (docs/fit.md, "Weights") */
static int setup_bench(fit_ctx *cx)
{
    const size_t nt = cx->nt, np = cx->np, S = cx->S, m = 1 + np, KS = S / 2 - 1;
    int status = GB_OK;
    int *codes = calloc(nt, sizeof *codes);
    char (*msgs)[1024] = calloc(nt, sizeof *msgs);
    cx->raw_noise = malloc(nt * m * sizeof *cx->raw_noise);
    const size_t B = 2 * cx->K;
    cx->te_exp = malloc(nt * B * sizeof *cx->te_exp);
    cx->te_sigma = malloc(nt * cx->K * sizeof *cx->te_sigma);
    cx->te_order_noise = malloc(nt * KS * sizeof *cx->te_order_noise);
    cx->ch_exp = malloc((nt * np * B + 1) * sizeof *cx->ch_exp);
    cx->ch_sigma = malloc((nt * np + 1) * sizeof *cx->ch_sigma);
    cx->ch_index_sigma = malloc((nt * np + 1) * sizeof *cx->ch_index_sigma);
    if (codes == NULL || msgs == NULL || cx->raw_noise == NULL || cx->te_exp == NULL ||
        cx->te_sigma == NULL || cx->te_order_noise == NULL || cx->ch_exp == NULL || cx->ch_sigma == NULL || cx->ch_index_sigma == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto out;
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(cx->jobs)
    for (long i = 0; i < (long)nt; i++) {
        int rc = gb_validate_bench_noise(cx->v0, (size_t)i, cx->raw_noise + (size_t)i * m,
                                         cx->te_order_noise + (size_t)i * KS);
        if (rc != GB_OK) {
            codes[i] = rc;
            snprintf(msgs[i], sizeof msgs[i], "%s", gb_error_message());
        }
    }
    for (size_t i = 0; i < nt; i++)
        if (codes[i] != GB_OK) {
            status = gb_error_set(codes[i], "%s", msgs[i]);
            goto out;
        }
    for (size_t i = 0; i < nt; i++) {
        const gb_test_result *tr = &cx->v0->tests[i];
        double rms;
        dft(cx, tr->exp.te_tsa, cx->te_exp + i * B);
        rms = orders_rms(cx, cx->te_exp + i * B);
        /* each order's own spread between revolutions (the TE's noise is not white),
         * never below the floor, a white noise of GB_FIT_NOISE_FLOOR x the TSA's rms */
        const double floor_ = GB_FIT_NOISE_FLOOR * rms * sqrt((double)S / 2.0);
        if (!(floor_ > 0.0)) {
            status = gb_error_set(GB_EDATA, "test '%s': the bench TE is constant: nothing to fit",
                                  tr->test->name);
            goto out;
        }
        for (size_t k = 0; k < cx->K; k++) {
            double on = cx->te_order_noise[i * KS + k];
            cx->te_sigma[i * cx->K + k] = isfinite(on) && on > floor_ ? on : floor_;
        }
        for (size_t k = 0; k < np; k++) {
            double *e = cx->ch_exp + (i * np + k) * B;
            dft(cx, tr->exp.chain->channels[k].tsa, e);
            skip_line_orders(cx, i, e);
            rms = orders_rms(cx, e);
            for (size_t j = 0; j < B; j++)
                e[j] = rms > 0.0 ? e[j] / rms : 0.0;
            double nz = cx->raw_noise[i * m + 1 + k];
            double sig = isfinite(nz) && nz > GB_FIT_NOISE_FLOOR * rms ? nz : GB_FIT_NOISE_FLOOR * rms;
            cx->ch_sigma[i * np + k] = rms > 0.0 ? sig / rms : NAN;
            /* an order's amplitude from S samples of noise sig: sig sqrt(2 / S) */
            cx->ch_index_sigma[i * np + k] = sig * sqrt(2.0 / (double)S);
        }
    }
out:
    free(codes);
    free(msgs);
    return status;
}

static void ctx_free(fit_ctx *cx)
{
    gb_validation_destroy(cx->v0);
    free(cx->te_exp);
    free(cx->cos_t);
    free(cx->sin_t);
    free(cx->te_sigma);
    free(cx->te_order_noise);
    free(cx->ch_exp);
    free(cx->ch_sigma);
    free(cx->ch_index_sigma);
    free(cx->raw_noise);
    free(cx->line_skip);
    free(cx->evals);
    free(cx->cache_z);
    free(cx->cache_f);
}

void gb_fit_result_destroy(gb_fit_result *r)
{
    if (r == NULL)
        return;
    free(r->params);
    free(r->correlation);
    free(r->singular_values);
    free(r->cost_history);
    free(r->evals);
    free(r->te_noise);
    free(r->te_order_noise);
    free(r->channel_noise);
    free(r);
}

/* ---- the solution: scaled Jacobian, covariance, identifiability --------------------------- */
static int analyse_solution(fit_ctx *cx, const double *x, const double *f0, gb_fit_result *r)
{
    const size_t P = cx->P, n = cx->n_res;
    const double h = cx->opt->fd_step;
    double *xs = calloc(P * P, sizeof *xs), *fs = calloc(P * n, sizeof *fs), *dy = malloc(P * sizeof *dy);
    int *which = calloc(P, sizeof *which);
    gsl_matrix *A = gsl_matrix_alloc(n, P), *V = gsl_matrix_alloc(P, P);
    gsl_vector *sv = gsl_vector_alloc(P), *work = gsl_vector_alloc(P);
    int status = GB_OK;
    if (xs == NULL || fs == NULL || dy == NULL || which == NULL || A == NULL || V == NULL || sv == NULL ||
        work == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto out;
    }
    /* one step h in y = ln x (log scale) or x / (hi - lo), inward at a bound */
    for (size_t c = 0; c < P; c++) {
        const gb_fit_param *p = &cx->par[c];
        which[c] = (int)c;
        memcpy(xs + c * P, x, P * sizeof *x);
        double xc = p->log_scale ? x[c] * exp(h) : x[c] + h * (p->hi - p->lo);
        dy[c] = h;
        if (xc > p->hi) {
            xc = p->log_scale ? x[c] * exp(-h) : x[c] - h * (p->hi - p->lo);
            dy[c] = -h;
        }
        xs[c * P + c] = xc;
    }
    if ((status = eval_many(cx, xs, P, fs, GB_FIT_EVAL_FINAL, which)) != GB_OK)
        goto out;
    double smax_col = 0.0;
    for (size_t c = 0; c < P; c++) {
        double ss = 0.0;
        for (size_t j = 0; j < n; j++) {
            double d = (fs[c * n + j] - f0[j]) / dy[c];
            gsl_matrix_set(A, j, c, d);
            ss += d * d;
        }
        r->params[c].sensitivity = sqrt(ss);
        smax_col = fmax(smax_col, sqrt(ss));
    }
    /* GSL's default handler aborts: off for the call, the caller's handler restored */
    gsl_error_handler_t *handler = gsl_set_error_handler_off();
    int svd = gsl_linalg_SV_decomp(A, V, sv, work);
    gsl_set_error_handler(handler);
    if (svd != GSL_SUCCESS) {
        status = gb_error_set(GB_EDATA, "fit: the SVD of the scaled Jacobian failed");
        goto out;
    }
    double s0 = gsl_vector_get(sv, 0);
    for (size_t i = 0; i < P; i++)
        r->singular_values[i] = gsl_vector_get(sv, i);
    double inflate = r->reduced_chi2 > 1.0 ? r->reduced_chi2 : 1.0;
    double cov[GB_FIT_MAX_PARAMS][GB_FIT_MAX_PARAMS];
    double null_share[GB_FIT_MAX_PARAMS];
    for (size_t a = 0; a < P; a++) {
        null_share[a] = 0.0;
        for (size_t b = 0; b < P; b++)
            cov[a][b] = 0.0;
    }
    for (size_t i = 0; i < P; i++) {
        double s = gsl_vector_get(sv, i);
        int tiny = !(s > GB_FIT_RCOND * s0);
        for (size_t a = 0; a < P; a++) {
            double va = gsl_matrix_get(V, a, i);
            if (tiny) {
                null_share[a] += va * va;
                continue;
            }
            for (size_t b = 0; b < P; b++)
                cov[a][b] += va * gsl_matrix_get(V, b, i) / (s * s);
        }
    }
    for (size_t a = 0; a < P; a++) {
        gb_fit_param *p = &r->params[a];
        double sy = sqrt(cov[a][a] * inflate);
        int undetermined = null_share[a] > 0.1;
        p->std_error = undetermined ? INFINITY : p->log_scale ? sy * fabs(p->value) : sy * (p->hi - p->lo);
        p->identifiable = 0;
        if (undetermined && !(p->sensitivity > GB_FIT_RCOND * smax_col)) {
            snprintf(p->reason, sizeof p->reason, "no effect on the objective: |dr/dy| = %.3g "
                     "(the largest parameter's is %.3g)", p->sensitivity, smax_col);
        } else if (undetermined) {
            int len = snprintf(p->reason, sizeof p->reason, "cannot be told apart from the other "
                               "free parameters: a singular value of the scaled Jacobian is below "
                               "%g x the largest (%.3g); it moves with", GB_FIT_RCOND, s0);
            for (size_t i = 0; i < P; i++) {
                if (gsl_vector_get(sv, i) > GB_FIT_RCOND * s0 || fabs(gsl_matrix_get(V, a, i)) < 0.1)
                    continue;
                for (size_t b = 0; b < P; b++)
                    if (b != a && fabs(gsl_matrix_get(V, b, i)) > 0.1 && len > 0 &&
                        (size_t)len < sizeof p->reason)
                        len += snprintf(p->reason + len, sizeof p->reason - (size_t)len, " %s",
                                        cx->par[b].key);
            }
        } else if (p->log_scale && !(sy <= GB_FIT_MAX_REL_STDERR)) {
            snprintf(p->reason, sizeof p->reason, "its relative standard error %.3g exceeds %g",
                     sy, GB_FIT_MAX_REL_STDERR);
        } else if (!p->log_scale && !(2.0 * p->std_error <= p->hi - p->lo)) {
            snprintf(p->reason, sizeof p->reason, "2 standard errors (%.3g) exceed its bound range "
                     "%.3g", 2.0 * p->std_error, p->hi - p->lo);
        } else {
            p->identifiable = 1;
            if (p->log_scale)
                snprintf(p->reason, sizeof p->reason, "relative standard error %.3g (at most %g)",
                         sy, GB_FIT_MAX_REL_STDERR);
            else
                snprintf(p->reason, sizeof p->reason, "2 standard errors (%.3g) within its bound "
                         "range %.3g", 2.0 * p->std_error, p->hi - p->lo);
        }
    }
    /* the standard errors hold only when the residuals are the bench's noise: a model that
     * cannot reproduce the bench (chi2 / dof far above 1) gives a value that is not a
     * measurement, however small its standard error (a fit of the shipped campaign called
     * mu identifiable at 0.32 against a true 0.056 at reduced chi2 300) */
    if (r->reduced_chi2 > GB_FIT_MAX_REDUCED_CHI2)
        for (size_t a = 0; a < P; a++) {
            gb_fit_param *p = &r->params[a];
            if (!p->identifiable)
                continue;
            p->identifiable = 0;
            snprintf(p->reason, sizeof p->reason, "the model does not reproduce the bench within "
                     "its measured noise (reduced chi2 %.3g > %g): the standard error %.3g assumes "
                     "it does, so the value is not a measurement (docs/fit.md)", r->reduced_chi2,
                     GB_FIT_MAX_REDUCED_CHI2, p->std_error);
        }
    for (size_t a = 0; a < P; a++)
        for (size_t b = 0; b < P; b++) {
            double d = cov[a][a] * cov[b][b];
            r->correlation[a * P + b] = isfinite(r->params[a].std_error) &&
                                        isfinite(r->params[b].std_error) && d > 0.0
                                        ? cov[a][b] / sqrt(d) : NAN;
        }
out:
    free(xs);
    free(fs);
    free(dy);
    free(which);
    gsl_matrix_free(A);
    gsl_matrix_free(V);
    gsl_vector_free(sv);
    gsl_vector_free(work);
    return status;
}

/* ---- the run -------------------------------------------------------------------------------- */
static int solve(fit_ctx *cx, gb_fit_result *r)
{
    const size_t P = cx->P, n = cx->n_res;
    const gb_fit_options *o = cx->opt;
    gsl_multifit_nlinear_fdf fdf = { .f = cb_f, .df = cb_df, .fvv = NULL, .n = n, .p = P,
                                     .params = cx };
    gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
    fp.trs = gsl_multifit_nlinear_trs_lmaccel;
    fp.scale = gsl_multifit_nlinear_scale_more;
    /* GSL's default handler aborts: off while solving, the caller's handler restored */
    gsl_error_handler_t *handler = gsl_set_error_handler_off();
    gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, n, P);
    gsl_vector *z0 = gsl_vector_alloc(P);
    int status = GB_OK;
    r->cost_history = malloc(((size_t)o->max_iter + 1) * sizeof *r->cost_history);
    if (w == NULL || z0 == NULL || r->cost_history == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t k = 0; k < P; k++)
        gsl_vector_set(z0, k, x_to_z(&cx->par[k], cx->par[k].start));
    gb_error_clear();
    if (gsl_multifit_nlinear_init(z0, &fdf, w) != GSL_SUCCESS) {
        status = gb_error_code() != GB_OK ? gb_error_code()
                 : gb_error_set(GB_EDATA, "fit: the start cannot be evaluated");
        goto out;
    }
    double chi2 = 0.0;
    gsl_vector *fv = gsl_multifit_nlinear_residual(w);
    gsl_blas_ddot(fv, fv, &chi2);
    r->chi2_start = chi2;
    r->cost_history[r->n_cost++] = chi2;
    snprintf(r->status, sizeof r->status, "stopped after %d iterations (--max-iter)", o->max_iter);
    for (int it = 0; it < o->max_iter; it++) {
        int rc = gsl_multifit_nlinear_iterate(w);
        if (rc == GSL_ENOPROG) {
            r->converged = 1;
            snprintf(r->status, sizeof r->status, "converged (no step lowers the cost further)");
            break;
        }
        if (rc != GSL_SUCCESS) {
            status = gb_error_code() != GB_OK ? gb_error_code()
                     : gb_error_set(GB_EDATA, "fit: iteration %d failed: %s", it + 1, gsl_strerror(rc));
            goto out;
        }
        r->iterations++;
        gsl_blas_ddot(fv, fv, &chi2);
        r->cost_history[r->n_cost++] = chi2;
        int stop = GB_OK;
        if (o->progress != NULL && o->progress((double)(it + 1) / o->max_iter, o->progress_user))
            stop = gb_error_set(GB_ECANCELLED, "cancelled");
        if (o->distributor != NULL && o->distributor->size > 1)   /* a cancel on one rank is all's */
            stop = gb_distributor_agree(o->distributor, stop);
        if (stop != GB_OK) {
            status = stop;
            goto out;
        }
        int info = 0;
        if (gsl_multifit_nlinear_test(o->xtol, o->gtol, o->ftol, &info, w) == GSL_SUCCESS) {
            r->converged = 1;
            snprintf(r->status, sizeof r->status, "converged (%s)",
                     info == 1 ? "small step" : info == 2 ? "small gradient" : "small change of the cost");
            break;
        }
    }
    gsl_vector *zs = gsl_multifit_nlinear_position(w);
    double x[GB_FIT_MAX_PARAMS] = {0};
    for (size_t k = 0; k < P; k++) {
        x[k] = z_to_x(&cx->par[k], gsl_vector_get(zs, k));
        r->params[k].value = x[k];
    }
    r->chi2 = chi2;
    r->reduced_chi2 = r->dof > 0 ? chi2 / (double)r->dof : NAN;
    double *f0 = malloc(n * sizeof *f0);
    if (f0 == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto out;
    }
    for (size_t j = 0; j < n; j++)
        f0[j] = gsl_vector_get(fv, j);
    status = analyse_solution(cx, x, f0, r);
    free(f0);
out:
    gsl_multifit_nlinear_free(w);
    gsl_vector_free(z0);
    gsl_set_error_handler(handler);
    return status;
}

int gb_fit_run(const gb_campaign *c, const gb_fit_free *free_params, size_t n_free,
               const gb_fit_options *opt, gb_fit_result **out)
{
    if (out != NULL)
        *out = NULL;
    if (c == NULL || out == NULL || (n_free > 0 && free_params == NULL))
        return gb_error_set(GB_EINVAL, "fit: NULL argument");
    if (n_free == 0)
        return gb_error_set(GB_EINVAL, "fit: no free parameter (--free KEY[=LO:HI])");
    if (n_free > GB_FIT_MAX_PARAMS)
        return gb_error_set(GB_EINVAL, "fit: %zu free parameters, at most %d", n_free, GB_FIT_MAX_PARAMS);
    gb_fit_options defaults;
    if (opt == NULL) {
        gb_fit_options_init(&defaults);
        opt = &defaults;
    }
    if (opt->max_iter < 1 || opt->jobs < 0 || !(opt->fd_step > 0.0) ||
        !(opt->use_te || opt->use_shapes || opt->use_trends))
        return gb_error_set(GB_EINVAL, "fit: bad options (max_iter %d >= 1, jobs %d >= 0, fd_step "
                            "%g > 0, at least one term)", opt->max_iter, opt->jobs, opt->fd_step);
    double t0 = gb_validate_now();
    const int multi = opt->distributor != NULL && opt->distributor->size > 1;
    int agreed = 0;
    fit_ctx cx;
    memset(&cx, 0, sizeof cx);
    cx.c = c;
    cx.opt = opt;
    cx.P = n_free;
    gb_fit_result *r = calloc(1, sizeof *r);
    if (r == NULL) {
        int e = gb_error_set(GB_ENOMEM, "out of memory");
        return multi ? gb_distributor_agree(opt->distributor, e) : e;
    }
    r->n_params = n_free;
    r->params = calloc(n_free, sizeof *r->params);
    r->correlation = calloc(n_free * n_free, sizeof *r->correlation);
    r->singular_values = calloc(n_free, sizeof *r->singular_values);
    int status = GB_OK;
    if (r->params == NULL || r->correlation == NULL || r->singular_values == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    cx.par = r->params;
    if ((status = setup_params(c, free_params, n_free, r->params)) != GB_OK)
        goto fail;
    cx.jobs = opt->jobs > 0 ? opt->jobs : omp_get_max_threads();
    r->jobs = cx.jobs;
    /* the start's validation: the bench side once, and the alignments of check 1 */
    gb_validate_options vo;
    gb_validate_options_init(&vo);
    vo.jobs = cx.jobs;
    cx.v0 = gb_validate_run(c, &vo);
    if (cx.v0 == NULL) {
        status = gb_error_code();
        goto fail;
    }
    cx.nt = c->n_tests;
    cx.np = c->n_pairs;
    cx.S = cx.v0->samples_per_rev;
    cx.K = opt->max_order > 0 && opt->max_order < cx.S / 2 ? opt->max_order : cx.S / 2 - 1;
    cx.cos_t = malloc(cx.S * sizeof *cx.cos_t);
    cx.sin_t = malloc(cx.S * sizeof *cx.sin_t);
    if (cx.cos_t == NULL || cx.sin_t == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    for (size_t m = 0; m < cx.S; m++) {
        cx.cos_t[m] = cos(2.0 * M_PI * (double)m / (double)cx.S);
        cx.sin_t[m] = sin(2.0 * M_PI * (double)m / (double)cx.S);
    }
    if ((status = line_orders(&cx)) != GB_OK || (status = setup_bench(&cx)) != GB_OK)
        goto fail;
    r->n_te = opt->use_te ? cx.nt * 2 * cx.K : 0;
    r->n_shape = opt->use_shapes ? cx.nt * cx.np * 2 * cx.K : 0;
    r->n_trend = opt->use_trends ? trend_count(&cx) : 0;
    cx.off_shape = r->n_te;
    cx.off_trend = r->n_te + r->n_shape;
    cx.n_res = r->n_residuals = r->n_te + r->n_shape + r->n_trend;
    if (cx.n_res <= n_free) {
        status = gb_error_set(GB_EINVAL, "fit: %zu residuals for %zu free parameters: the campaign "
                              "says too little", cx.n_res, n_free);
        goto fail;
    }
    /* the shapes' orders on a line harmonic are zero on both sides: not compared */
    size_t skipped = opt->use_shapes ? cx.n_line_skip * cx.np * 2 : 0;
    if (cx.n_res <= n_free + skipped) {
        status = gb_error_set(GB_EINVAL, "fit: %zu residuals, %zu of them on line harmonics, for %zu "
                              "free parameters: the campaign says too little", cx.n_res, skipped, n_free);
        goto fail;
    }
    r->dof = cx.n_res - n_free - skipped;
    cx.cache_z = malloc(n_free * sizeof *cx.cache_z);
    cx.cache_f = malloc(cx.n_res * sizeof *cx.cache_f);
    r->n_tests = cx.nt;
    r->te_noise = malloc(cx.nt * sizeof *r->te_noise);
    r->n_te_orders = cx.K;
    r->te_order_noise = malloc(cx.nt * cx.K * sizeof *r->te_order_noise);
    r->channel_noise = malloc((cx.nt * cx.np + 1) * sizeof *r->channel_noise);
    if (cx.cache_z == NULL || cx.cache_f == NULL || r->te_noise == NULL || r->te_order_noise == NULL ||
        r->channel_noise == NULL) {
        status = gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    for (size_t i = 0; i < cx.nt; i++) {
        /* the white noise of the same sum of squares over the orders fitted, as a TSA
         * sample's standard error (m) */
        double ss = 0.0;
        for (size_t k = 0; k < cx.K; k++)
            ss += cx.te_sigma[i * cx.K + k] * cx.te_sigma[i * cx.K + k];
        r->te_noise[i] = sqrt(ss / (double)cx.K) * sqrt(2.0 / (double)cx.S);
        for (size_t k = 0; k < cx.K; k++)
            r->te_order_noise[i * cx.K + k] = 2.0 * cx.te_sigma[i * cx.K + k] / (double)cx.S;
        for (size_t k = 0; k < cx.np; k++)
            r->channel_noise[i * cx.np + k] = cx.ch_index_sigma[i * cx.np + k] / sqrt(2.0 / (double)cx.S);
    }
    /* the set-up ran on every rank: a failure on one (a recording it cannot read) is all's
     * before the first gathered evaluation (the other ranks would wait for it there) */
    agreed = 1;
    if (multi && (status = gb_distributor_agree(opt->distributor, GB_OK)) != GB_OK)
        goto fail;
    if ((status = solve(&cx, r)) != GB_OK)
        goto fail;
    r->start_params = c->params;
    r->calibrated = c->params;
    for (size_t k = 0; k < n_free; k++) {
        if (!r->params[k].identifiable)
            continue;
        char buf[160];
        snprintf(buf, sizeof buf, "%s=%.17g", r->params[k].key, r->params[k].value);
        if ((status = gb_params_set(&r->calibrated, buf)) != GB_OK)
            goto fail;
    }
    r->evals = cx.evals;
    r->n_evals = cx.n_evals;
    cx.evals = NULL;
    ctx_free(&cx);
    r->seconds = gb_validate_now() - t0;
    *out = r;
    return GB_OK;
fail:
    if (multi && !agreed)   /* the others are in the agreement before the solver */
        status = gb_distributor_agree(opt->distributor, status);
    ctx_free(&cx);
    gb_fit_result_destroy(r);
    return status;
}
