/* The verdicts of a validation (docs/validate.md): a metric against its tolerance, and
 * the count of the judged checks of every test and series. Shared by validate.c (check
 * 1) and series.c (check 2). */
#include "gearbench/validate.h"
#include "validate_internal.h"

#include <math.h>
#include <stddef.h>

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
