/* gearbench/fit.h — calibrating the model to a campaign (docs/fit.md): the free
 * parameters of the campaign's parameter file, each bounded by a transform, are found by
 * weighted nonlinear least squares (GSL's gsl_multifit_nlinear: trust-region
 * Levenberg-Marquardt with geodesic acceleration) on what the validation's checks
 * compare: the TE TSAs (absolute, m), the channels' TSA shapes and the check-2 index
 * trends, each residual divided by the bench's measured noise (the spread between
 * revolutions). The Jacobian is taken by finite differences, its columns (and the
 * tests within each) evaluated in parallel (OpenMP): the result does not depend on the
 * thread count, bit for bit. Every parameter is reported with its start, value,
 * standard error, whether the data determine it, and why not.
 *
 * Computes in memory and never writes; fit.json, the calibrated params.ini, the page
 * and the before/after validations are written by the report layer (gb_fit_to_dir).
 * Errors: GB_EINVAL (a bad free parameter or option, the message naming it: an unknown
 * or non-numeric key, a key given twice, LO >= HI, bounds outside the key's physical
 * range, a start outside its bounds), the errors of gb_validate_run (the campaign
 * cannot be run), GB_EDATA (a model evaluation failed), GB_ENOMEM.
 * Nothing here prints. GSL's error handler is switched off while the fit calls GSL and
 * restored after (gsl_set_error_handler is process-wide: do not change it from another
 * thread meanwhile). */
#ifndef GEARBENCH_FIT_H
#define GEARBENCH_FIT_H

#include "gearbench/api.h"
#include "gearbench/distribute.h"

#include <stddef.h>
#include <jansson.h>

#include "gearbench/model.h"
#include "gearbench/validate.h"

#ifdef __cplusplus
extern "C" {
#endif

/* fit.json "schema_version" */
#define GB_FIT_SCHEMA_VERSION 1
#define GB_FIT_MAX_PARAMS 32
/* A bench TSA's noise is never taken below this fraction of its rms (a bench that is
 * the model itself has next to no spread between revolutions): docs/fit.md, "Weights". */
#define GB_FIT_NOISE_FLOOR 1e-3
/* Identifiability (docs/fit.md): a parameter is not identifiable when its relative
 * standard error (log-scaled) exceeds this, or (linear) when 2 stderr exceed its
 * bound range; and when the scaled Jacobian's singular values below
 * GB_FIT_RCOND x the largest hold a share of it above 10 % (it has no effect on
 * the objective, or cannot be told apart from the others). */
#define GB_FIT_MAX_REL_STDERR 0.5
#define GB_FIT_RCOND 1e-8
/* Model adequacy (docs/fit.md, "When the model cannot reproduce the bench"): the standard
 * errors assume the residuals are the bench's noise; above this reduced chi2 they are
 * dominated by what the model lacks, and no parameter is called identifiable (each
 * keeps its start in the calibrated params.ini), whatever its standard error. */
#define GB_FIT_MAX_REDUCED_CHI2 4.0

/* One free parameter: a numeric key of the parameter file ("section.key"), bounded in
 * file units, lo < hi, both NAN for the default bounds (start / 10 .. start x 10 within
 * the key's physical range, for a start > 0). */
typedef struct gb_fit_free {
    char key[96];
    double lo, hi;
} gb_fit_free;

/* Parse "KEY" or "KEY=LO:HI" (the CLI's --free). GB_EINVAL for a malformed spec
 * (naming it), LO >= HI, a non-finite bound; the key itself is checked by
 * gb_fit_run (against the campaign's parameters). */
GB_API int gb_fit_free_parse(const char *spec, gb_fit_free *out);

typedef struct gb_fit_options {
    int jobs;             /* threads, 0 = OpenMP's default (all cores) */
    int max_iter;         /* Levenberg-Marquardt iterations, >= 1 (default 25) */
    double xtol, gtol, ftol;  /* gsl_multifit_nlinear_test (default 1e-6, 1e-8, 1e-10) */
    double fd_step;       /* finite-difference step in the transformed parameters
                             (default 1e-3; docs/fit.md) */
    int use_te, use_shapes, use_trends;   /* the objective's three terms (default all 1) */
    size_t max_order;     /* the TSAs enter as their orders 1..max_order (default
                             GB_RESULTS_MAX_ORDER, what results.json and the report show;
                             0 or >= S/2: every order below S/2) */
    gb_progress_fn progress;  /* after each iteration: fraction of max_iter done; a
                                 non-zero return cancels (GB_ECANCELLED). May be NULL */
    void *progress_user;
    double line_Hz;       /* > 0: the channel shapes leave out every order that falls on a
                             harmonic of this line frequency (|k - m line_Hz / f_w| < 1 / R,
                             f_w the bench's mean worm speed, R its revolutions: where the
                             TSA keeps a line pick-up), on both sides, and the dof counts
                             only the orders compared (docs/fit.md); 0: none; NAN (the default):
                             the campaign's line_frequency_hz, none when it has none */
    /* The ranks the evaluations are spread over (gearbench/distribute.h, docs/mpi.md);
     * NULL: the serial one. With more than one rank every rank calls gb_fit_run with the
     * same campaign and options: each evaluation's (point, test) tasks are split in
     * blocks over the ranks (OpenMP inside each), gathered to every rank, and every rank
     * runs the solver on the same numbers, so every rank returns the same result, bit for
     * bit the serial one. progress may be set on one rank only (rank 0): a cancel there
     * is agreed by all. */
    const gb_distributor *distributor;
    int periodic;         /* 1 (the default): each evaluation's simulations are periodic
                             records (gb_params.periodic_record, docs/fit.md "Speed"): one
                             worm revolution integrated after the settling, repeated over the
                             record; 0: every simulation integrates its whole record, as
                             gb_validate_run does */
} gb_fit_options;

GB_API void gb_fit_options_init(gb_fit_options *opt);

typedef struct gb_fit_param {
    char key[96];
    const char *unit;     /* the file unit ("" for ratios), static */
    double lo, hi;        /* bounds, file units */
    int log_scale;        /* 1: x = exp(ln lo + (ln hi - ln lo) s(z)), 0: x = lo + (hi - lo) s(z),
                             s the logistic function (lo > 0 gives the log scale) */
    double start, value;  /* file units */
    double std_error;     /* file units, from the scaled J^T J (INFINITY: not determined) */
    double sensitivity;   /* |d r / d y|, y = ln x (log scale) or x / (hi - lo): the weighted
                             residuals' change per unit of y at the solution */
    int identifiable;     /* 1: the data determine it; 0: see reason */
    char reason[256];     /* why it is (not) identifiable, with the numbers */
} gb_fit_param;

typedef enum gb_fit_eval_kind {
    GB_FIT_EVAL_F = 0,        /* the residuals at a trial point */
    GB_FIT_EVAL_JACOBIAN = 1, /* one finite-difference column (param = its index) */
    GB_FIT_EVAL_FINAL = 2     /* a column of the scaled Jacobian at the solution */
} gb_fit_eval_kind;

typedef struct gb_fit_eval {
    gb_fit_eval_kind kind;
    int param;            /* the column's parameter, -1 for GB_FIT_EVAL_F */
    double chi2;          /* sum of the squared weighted residuals there */
    double seconds;       /* wall time of this evaluation (its simulations) */
} gb_fit_eval;

typedef struct gb_fit_result {
    size_t n_params;
    gb_fit_param *params;         /* [n_params], in the order given */
    double *correlation;          /* [n_params^2] row-major; NAN where a stderr is infinite */
    double *singular_values;      /* [n_params] of the scaled Jacobian, descending */
    size_t n_residuals, n_te, n_shape, n_trend;   /* residuals, by term */
    size_t dof;                   /* n_residuals - n_params */
    double chi2_start, chi2;      /* sum of squared weighted residuals, start and end */
    double reduced_chi2;          /* chi2 / dof; the covariance is multiplied by
                                     max(1, reduced_chi2) (docs/fit.md) */
    size_t iterations;
    int converged;                /* 1: the test of gsl_multifit_nlinear_test held */
    char status[256];             /* "converged (small step)", "stopped after 25 iterations" ... */
    size_t n_cost;
    double *cost_history;         /* [n_cost] chi2 at the start and after each iteration */
    size_t n_evals;
    gb_fit_eval *evals;           /* [n_evals] every evaluation, in the order run */
    size_t n_tests;
    double *te_noise;             /* [n_tests] m: the white noise, as a TSA sample's standard
                                     error, with the same sum of squares over the orders
                                     fitted as the TE's weights (te_order_noise) */
    size_t n_te_orders;           /* K, the orders 1..K the TSAs enter with */
    double *te_order_noise;       /* [n_tests K] m, test i's order k at [i K + k - 1]: the
                                     weight of its TE residuals, the standard error of the
                                     real and imaginary parts of the TE TSA's order k in the
                                     units of an order's amplitude (2/S times the DFT's): its
                                     spread between revolutions, at least the floor
                                     (docs/fit.md, "Weights") */
    double *channel_noise;        /* [n_tests x n_pairs] channel units, the bench TSAs' noise */
    gb_params start_params;       /* the campaign's parameters */
    gb_params calibrated;         /* the start with every identifiable value fitted (a
                                     parameter the data cannot determine keeps its start) */
    int jobs;
    double seconds;               /* wall time of the whole fit */
} gb_fit_result;

/* Fit the free parameters of the campaign's model to its bench recordings: the
 * validation of the start (gb_validate_run; its TE and channel alignments are kept for
 * the whole fit), the bench noise, the trust-region iterations, and the scaled
 * Jacobian at the solution for the standard errors and identifiability. Every key must
 * be a numeric key of the parameter file, given once, with lo < start < hi inside the
 * key's physical range (gb_params_range): GB_EINVAL naming the key otherwise, checked
 * before any work.
 * opt may be NULL (defaults). *out is new (gb_fit_result_destroy). */
GB_API int gb_fit_run(const gb_campaign *c, const gb_fit_free *free_params, size_t n_free,
                      const gb_fit_options *opt, gb_fit_result **out);
GB_API void gb_fit_result_destroy(gb_fit_result *r);   /* NULL is a no-op */

#ifdef __cplusplus
}
#endif
#endif
