/* The verdicts of a validation (docs/validate.md): a metric against its tolerance, and
 * the count of the judged checks of every test and series. Shared by validate.c (check
 * 1) and series.c (check 2). */
#include "gearbench/validate.h"
#include "validate_internal.h"

#include "gearbench/error.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* 1 pass, 0 fail, -1 not judged; a NaN metric fails a judged tolerance */
int gb_validate_judge_min(double value, double min)
{
    if (isnan(min))
        return -1;
    return value >= min ? 1 : 0;
}

int gb_validate_judge_max(double value, double max)
{
    if (isnan(max))
        return -1;
    return value <= max ? 1 : 0;
}

void gb_validate_count_checks(gb_validation *v)
{
    size_t checks = 0, failed = 0;
#define COUNT(p) do { if ((p) >= 0) { checks++; failed += (p) == 0; } } while (0)
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_test_result *t = &v->tests[i];
        COUNT(t->te_correlation_pass);
        COUNT(t->te_nrmse_pass);
        COUNT(t->te_magnitude_pass);
        COUNT(t->speed_pass);
        COUNT(t->torque_pass);
        for (size_t k = 0; k < v->campaign->n_pairs; k++) {
            const gb_pair_result *pr = &t->pairs[k];
            int a = gb_validate_judge_min(pr->shape.correlation, v->campaign->tol.channel_correlation_min);
            int b = gb_validate_judge_max(pr->shape.nrmse, v->campaign->tol.channel_nrmse_max);
            COUNT(a);
            COUNT(b);
            COUNT(pr->magnitude_pass);   /* -1 unless the pair has a housing FRF and a tolerance */
        }
    }
    for (size_t s = 0; s < v->n_series; s++) {
        for (size_t k = 0; k < v->campaign->n_pairs; k++) {
            COUNT(v->series[s].pairs[k].agreement_pass);
            COUNT(v->series[s].pairs[k].difference_pass);
        }
    }
    for (size_t i = 0; i < v->n_runups; i++) {
        const gb_runup_result *r = &v->runups[i];
        for (size_t k = 0; k < r->n_cuts; k++) {
            COUNT(r->cuts[k].correlation_pass);
            COUNT(r->cuts[k].peak_speed_pass);
            COUNT(r->cuts[k].peak_ratio_pass);
        }
    }
#undef COUNT
    v->checks = checks;
    v->failed = failed;
    v->pass = failed == 0;
}

/* The line rule (docs/validate.md, "Line pick-up"): a fixed-frequency pick-up (the mains
 * and its harmonics) is left out where the frequency compared lies within the
 * comparison's resolution of one of its multiples. Check 1, the fit and check 3 ask the
 * same question, each with its own resolution. */
int gb_validate_on_line(double f_Hz, double half_width_Hz, double line_Hz)
{
    if (!(line_Hz > 0.0) || !(f_Hz > 0.0))
        return 0;
    double m = floor(f_Hz / line_Hz + 0.5);
    return m >= 1.0 && fabs(f_Hz - m * line_Hz) < half_width_Hz;
}

size_t gb_validate_line_orders(double line_Hz, double mean_rpm, size_t revolutions, size_t K,
                               unsigned char *mask)
{
    const double fw = mean_rpm / 60.0;
    size_t n = 0;
    for (size_t k = 1; k <= K; k++) {
        /* order k of a TSA over R revolutions is 1 / R orders wide: fw / R Hz */
        mask[k - 1] = revolutions > 0 && gb_validate_on_line((double)k * fw, fw / (double)revolutions,
                                                             line_Hz);
        n += mask[k - 1];
    }
    return n;
}

int gb_validate_remove_orders(const double *x, size_t S, const unsigned char *mask, size_t K, double *out)
{
    double *cs = malloc(S * sizeof *cs), *sn = malloc(S * sizeof *sn);
    if (cs == NULL || sn == NULL) {
        free(cs);
        free(sn);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    for (size_t m = 0; m < S; m++) {
        cs[m] = cos(2.0 * M_PI * (double)m / (double)S);
        sn[m] = sin(2.0 * M_PI * (double)m / (double)S);
    }
    if (out != x)
        memcpy(out, x, S * sizeof *out);
    for (size_t k = 1; k <= K && k <= S / 2; k++) {
        if (!mask[k - 1])
            continue;
        /* the orders are orthogonal on the grid: subtracting one leaves the others */
        double a = 0.0, b = 0.0;
        size_t m = 0;
        for (size_t j = 0; j < S; j++) {
            a += x[j] * cs[m];
            b += x[j] * sn[m];
            m += k;
            if (m >= S)
                m -= S;
        }
        double g = 2 * k == S ? 1.0 / (double)S : 2.0 / (double)S;
        a *= g;
        b *= g;
        m = 0;
        for (size_t j = 0; j < S; j++) {
            out[j] -= a * cs[m] + b * sn[m];
            m += k;
            if (m >= S)
                m -= S;
        }
    }
    free(cs);
    free(sn);
    return GB_OK;
}
