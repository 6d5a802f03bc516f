/* Shared by the files of src/validate (not installed): the pieces of a validation run
 * that live in separate files, and small helpers. */
#ifndef GB_VALIDATE_INTERNAL_H
#define GB_VALIDATE_INTERNAL_H

#include "gearbench/validate.h"

/* monotonic wall clock, s */
double gb_validate_now(void);
/* 1 pass, 0 fail (also for a NaN value), -1 not judged (NaN tolerance) */
int gb_validate_judge_min(double value, double min);
int gb_validate_judge_max(double value, double max);
/* check 2: v->series from v->tests (series.c) */
int gb_validate_series(gb_validation *v);
void gb_validate_series_free(gb_validation *v);
/* the paper's findings (findings.c) */
int gb_validate_findings(gb_validation *v);
/* check 3: v->runups from the campaign's run-up tests (runup_check.c); jobs as
 * gb_validate_options.jobs */
int gb_validate_runups(gb_validation *v, int jobs);
void gb_validate_runups_free(gb_validation *v);
/* v->checks, v->failed, v->pass */
void gb_validate_count_checks(gb_validation *v);

/* The line rule (checks.c, docs/validate.md "Line pick-up"), one for check 1, the fit
 * and check 3: 1 when f_Hz lies within half_width_Hz of a multiple m >= 1 of line_Hz;
 * 0 otherwise, and always when line_Hz is not > 0 (no line frequency given). */
int gb_validate_on_line(double f_Hz, double half_width_Hz, double line_Hz);
/* The orders 1..K of a TSA over `revolutions` revolutions at mean_rpm (worm) that lie on
 * a line harmonic: order k (k f_w Hz) within its width over the record, f_w / R, of a
 * multiple of line_Hz. mask[K]: mask[k - 1] = 1 for a line order. Returns their number. */
size_t gb_validate_line_orders(double line_Hz, double mean_rpm, size_t revolutions, size_t K,
                               unsigned char *mask);
/* x[S] (one revolution) with the orders k <= min(K, S/2) of mask[K] removed, into
 * out[S] (may be x): each order's cosine and sine projected out. GB_ENOMEM. */
int gb_validate_remove_orders(const double *x, size_t S, const unsigned char *mask, size_t K, double *out);


/* For the calibration (fit.c): the model side of test i of v's campaign simulated with
 * `base` in place of the campaign's parameters (at the test's operating point, as
 * gb_validate_run does) and run through the same chain into *out (free it with
 * gb_validate_run_result_free; zeroed on error), with the tapes of
 * gb_validate_model_tapes for the same base (NULL: ideal tapes). Thread-safe on a
 * finished validation. */
int gb_validate_model_test(const gb_validation *v, const gb_params *base, const gb_model_tapes *tapes,
                           size_t i, gb_run_result *out);
/* The model with `base` through the campaign's tape calibration (docs/fit.md, "The TE
 * through the calibration"): its calibration run simulated (the bench's calibration
 * speed, length and load), its pulses made through the bench's calibrated stripes, and
 * its own stripes estimated from them as the bench's are, into *out (zeroed: ideal
 * tapes when v has no calibrated worm tape). gb_validate_model_test then processes
 * the model's tests with them; pass the same base to both. Thread-safe. */
int gb_validate_model_tapes(const gb_validation *v, const gb_params *base, gb_model_tapes *out);
void gb_validate_model_tapes_free(gb_model_tapes *t);
void gb_validate_run_result_free(gb_run_result *r);
/* The bench recording of test i read and processed as gb_validate_run does, keeping the
 * revolutions: noise[0] the TE's and noise[1 + k] pair k's spread between revolutions,
 * as the standard error of a TSA sample (docs/fit.md, "Weights"); NAN below two
 * revolutions. noise[1 + n_pairs]. te_order_noise (NULL, or [S/2 - 1]): the TE TSA's
 * order k = 1..S/2 - 1 at [k - 1], the standard error of its real and imaginary parts
 * (unnormalised DFT, sum_j tsa[j] e^{-2 pi i j k / S}) from the same spread. */
int gb_validate_bench_noise(const gb_validation *v, size_t i, double *noise, double *te_order_noise);
/* Orders 1..K of x[S] as an unnormalised DFT, out[2 (k - 1)] + i out[2 (k - 1) + 1] =
 * sum_j x[j] e^{-2 pi i j k / S}, from the tables cos_t[m], sin_t[m] of 2 pi m / S (the
 * fit's residuals and the TE's noise per order alike). */
void gb_validate_dft_orders(const double *x, size_t S, size_t K, const double *cos_t,
                            const double *sin_t, double *out);

/* The housing path (housing_path.c, docs/validate.md "[housing]"): *orders = the highest
 * order of pair k the FRF multiplies at test t (orders 1..K with K f_w at most the bench
 * channel's Nyquist frequency bench_rate_Hz / 2 and K < S/2; 0 without an FRF);
 * GB_ECONFIG naming the file, the test and the frequency when the FRF does not cover
 * f_w .. K f_w. */
int gb_validate_housing_orders(const gb_campaign *c, size_t k, const gb_campaign_test *t,
                               double bench_rate_Hz, size_t samples_per_rev, size_t *orders);
/* Every pair of num (the model's run of test t) with an FRF: TSA, orders and index
 * replaced by those of the force through the FRF (order k times H(k f_w), the mean and
 * the orders above the bench's Nyquist set to 0), its unit by the bench channel's (from
 * exp, may be NULL). bench_rate_Hz[n_pairs]. */
int gb_validate_housing_apply(const gb_campaign *c, const gb_campaign_test *t, const gb_run_result *exp,
                              const double *bench_rate_Hz, gb_run_result *num);

#endif
