/* Check 2 (docs/validate.md, paper Figs. 15-22): the Index_TSA of each pair of channels along
 * the tests at one torque ordered by speed, and along the tests at one speed ordered by
 * torque; each series normalised by its maximum, then the trend agreement (sign of the
 * successive changes) and the largest normalised difference, judged against the
 * campaign's tolerances. */
#include "gearbench/validate.h"
#include "gearbench/error.h"
#include "validate_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* operating points written in a campaign are compared as numbers: 1200 == 1200.0 */
static int same_value(double a, double b)
{
    return fabs(a - b) <= 1e-9 * fmax(1.0, fmax(fabs(a), fabs(b)));
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

void gb_validate_series_free(gb_validation *v)
{
    if (v->series == NULL)
        return;
    for (size_t s = 0; s < v->n_series; s++) {
        gb_series_result *sr = &v->series[s];
        if (sr->pairs != NULL)
            for (size_t k = 0; k < v->campaign->n_pairs; k++) {
                free(sr->pairs[k].exp);
                free(sr->pairs[k].num);
                free(sr->pairs[k].exp_n);
                free(sr->pairs[k].num_n);
            }
        free(sr->pairs);
        free(sr->tests);
        free(sr->x);
    }
    free(v->series);
    v->series = NULL;
    v->n_series = 0;
}

/* distinct values of the fixed quantity, ascending */
static size_t distinct(const gb_validation *v, gb_series_kind kind, double *out)
{
    size_t n = 0;
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_campaign_test *t = v->tests[i].test;
        double f = kind == GB_SERIES_SPEED ? t->gear_torque_Nm : t->worm_speed_rpm;
        int seen = 0;
        for (size_t j = 0; j < n; j++)
            seen |= same_value(out[j], f);
        if (!seen)
            out[n++] = f;
    }
    qsort(out, n, sizeof *out, cmp_double);
    return n;
}

static int fill_series(gb_validation *v, gb_series_result *sr)
{
    const gb_campaign *c = v->campaign;
    const gb_tolerances *tol = &c->tol;
    sr->pairs = calloc(c->n_pairs, sizeof *sr->pairs);
    if (sr->pairs == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    for (size_t k = 0; k < c->n_pairs; k++) {
        gb_series_pair *sp = &sr->pairs[k];
        sp->exp = malloc(sr->n * sizeof *sp->exp);
        sp->num = malloc(sr->n * sizeof *sp->num);
        sp->exp_n = malloc(sr->n * sizeof *sp->exp_n);
        sp->num_n = malloc(sr->n * sizeof *sp->num_n);
        if (sp->exp == NULL || sp->num == NULL || sp->exp_n == NULL || sp->num_n == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t i = 0; i < sr->n; i++) {
            const gb_pair_result *pr = &v->tests[sr->tests[i]].pairs[k];
            sp->exp[i] = pr->index_exp;
            sp->num[i] = pr->index_num;
        }
        /* an all-zero series has no trend: NaN metrics, which fail a judged tolerance */
        if (gb_normalize_max(sp->exp, sr->n, sp->exp_n) != GB_OK)
            for (size_t i = 0; i < sr->n; i++)
                sp->exp_n[i] = NAN;
        if (gb_normalize_max(sp->num, sr->n, sp->num_n) != GB_OK)
            for (size_t i = 0; i < sr->n; i++)
                sp->num_n[i] = NAN;
        if (gb_trend_compare(sp->exp, sp->num, sr->n, &sp->trend) != GB_OK) {
            if (gb_error_code() != GB_EDATA)
                return gb_error_code();
            sp->trend.agreement = NAN;
            sp->trend.max_difference = NAN;
            sp->trend.exp_rising = sp->trend.num_rising = 0;
        }
        sp->agreement_pass = gb_validate_judge_min(sp->trend.agreement, tol->trend_agreement_min);
        sp->difference_pass = gb_validate_judge_max(sp->trend.max_difference,
                                                    tol->normalized_difference_max);
        sp->pass = (sp->agreement_pass < 0 && sp->difference_pass < 0)
                       ? -1 : (sp->agreement_pass != 0 && sp->difference_pass != 0);
    }
    gb_error_clear();
    return GB_OK;
}

/* the tests of one series, sorted by the varying quantity (stable on campaign order) */
static size_t members(const gb_validation *v, gb_series_kind kind, double fixed, size_t *idx,
                      double *x)
{
    size_t n = 0;
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_campaign_test *t = v->tests[i].test;
        double f = kind == GB_SERIES_SPEED ? t->gear_torque_Nm : t->worm_speed_rpm;
        if (!same_value(f, fixed))
            continue;
        double xi = kind == GB_SERIES_SPEED ? t->worm_speed_rpm : t->gear_torque_Nm;
        size_t j = n++;
        while (j > 0 && x[j - 1] > xi) {
            x[j] = x[j - 1];
            idx[j] = idx[j - 1];
            j--;
        }
        x[j] = xi;
        idx[j] = i;
    }
    return n;
}

int gb_validate_series(gb_validation *v)
{
    const size_t nt = v->n_tests;
    double *fixed = malloc((nt > 0 ? nt : 1) * sizeof *fixed);
    size_t *idx = malloc((nt > 0 ? nt : 1) * sizeof *idx);
    double *x = malloc((nt > 0 ? nt : 1) * sizeof *x);
    v->series = calloc(2 * (nt > 0 ? nt : 1), sizeof *v->series);
    v->n_series = 0;
    int rc = GB_OK;
    if (fixed == NULL || idx == NULL || x == NULL || v->series == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    for (int kind = GB_SERIES_SPEED; kind <= GB_SERIES_TORQUE && rc == GB_OK; kind++) {
        size_t nf = distinct(v, (gb_series_kind)kind, fixed);
        for (size_t f = 0; f < nf && rc == GB_OK; f++) {
            size_t n = members(v, (gb_series_kind)kind, fixed[f], idx, x);
            /* a series needs two different operating points to have a trend */
            if (n < 2 || same_value(x[0], x[n - 1]))
                continue;
            gb_series_result *sr = &v->series[v->n_series++];
            sr->kind = (gb_series_kind)kind;
            sr->fixed = fixed[f];
            sr->n = n;
            sr->tests = malloc(n * sizeof *sr->tests);
            sr->x = malloc(n * sizeof *sr->x);
            if (sr->tests == NULL || sr->x == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            memcpy(sr->tests, idx, n * sizeof *idx);
            memcpy(sr->x, x, n * sizeof *x);
            rc = fill_series(v, sr);
        }
    }
done:
    free(fixed);
    free(idx);
    free(x);
    return rc;
}
