/* The model's bearing force through a pair's measured housing FRF (docs/validate.md,
 * "The housing path: [housing]"): a TSA of a steady test at worm speed f_w holds orders
 * k at k f_w, and a linear filter acts on a periodic signal order by order, so the
 * model's order k times H(k f_w) is exactly the TSA the bench's accelerometer would
 * give. Orders above the bench channel's Nyquist frequency (which the bench cannot hold)
 * and the mean (a static force, which an AC-coupled accelerometer does not see) are set
 * to zero. Used by the validation (check 1, check 2) and the fit's model side. */
#include "gearbench/validate.h"
#include "gearbench/dsp.h"
#include "gearbench/error.h"
#include "validate_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int gb_validate_housing_orders(const gb_campaign *c, size_t k, const gb_campaign_test *t,
                               double bench_rate_Hz, size_t samples_per_rev, size_t *orders)
{
    const gb_campaign_pair *pp = &c->pairs[k];
    *orders = 0;
    if (pp->frf == NULL)
        return GB_OK;
    const double fw = t->worm_speed_rpm / 60.0;
    size_t K = samples_per_rev / 2 - 1;
    double nyq = 0.5 * bench_rate_Hz;
    if (isfinite(nyq) && nyq > 0.0 && (double)K * fw > nyq)
        K = (size_t)floor(nyq / fw);
    double lo, hi;
    gb_housing_frf_lines(pp->frf, &lo, &hi);
    if (K >= 1 && (fw < lo || (double)K * fw > hi))
        return gb_error_set(GB_ECONFIG, "%s:%d: [housing] '%s': test '%s' compares orders 1..%zu at "
                            "%g Hz worm speed (%g .. %g Hz, up to the bench channel's Nyquist "
                            "frequency %g Hz), but '%s' covers %g .. %g Hz only: %g Hz is outside it",
                            c->path, pp->housing_line, pp->bench, t->name, K, fw, fw, (double)K * fw,
                            nyq, pp->housing, lo, hi, fw < lo ? fw : (double)K * fw);
    *orders = K;
    return GB_OK;
}

int gb_validate_housing_apply(const gb_campaign *c, const gb_campaign_test *t, const gb_run_result *exp,
                              const double *bench_rate_Hz, gb_run_result *num)
{
    const size_t S = num->chain->samples_per_rev;
    double *amp = NULL, *ph = NULL, *cr = NULL, *ci = NULL, *cs = NULL, *y = NULL;
    gb_orders *o = NULL;
    int rc = GB_OK;
    for (size_t k = 0; k < c->n_pairs && rc == GB_OK; k++) {
        if (c->pairs[k].frf == NULL)
            continue;
        size_t K;
        if ((rc = gb_validate_housing_orders(c, k, t, bench_rate_Hz[k], S, &K)) != GB_OK)
            break;
        if (o == NULL) {
            o = gb_orders_create(S);
            amp = malloc(S / 2 * sizeof *amp);
            ph = malloc(S / 2 * sizeof *ph);
            cr = malloc(S / 2 * sizeof *cr);
            ci = malloc(S / 2 * sizeof *ci);
            cs = malloc(2 * S * sizeof *cs);
            y = malloc(S * sizeof *y);
            if (o == NULL || amp == NULL || ph == NULL || cr == NULL || ci == NULL || cs == NULL ||
                y == NULL) {
                rc = o == NULL ? gb_error_code() : gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            for (size_t m = 0; m < S; m++) {
                cs[2 * m] = cos(2.0 * M_PI * (double)m / (double)S);
                cs[2 * m + 1] = sin(2.0 * M_PI * (double)m / (double)S);
            }
        }
        gb_chain_channel *ch = &num->chain->channels[k];
        if ((rc = gb_orders_execute(o, ch->tsa, amp, ph)) != GB_OK)
            break;
        /* c_k = A_k e^{j phi_k} H(k f_w): y_j = sum_k Re(c_k e^{j 2 pi k j / S}) */
        const double fw = t->worm_speed_rpm / 60.0;
        for (size_t q = 1; q <= K; q++) {
            double hr, hi;
            if ((rc = gb_housing_frf_eval(c->pairs[k].frf, (double)q * fw, &hr, &hi)) != GB_OK)
                break;
            double ar = amp[q] * cos(ph[q]), ai = amp[q] * sin(ph[q]);
            cr[q] = ar * hr - ai * hi;
            ci[q] = ar * hi + ai * hr;
        }
        if (rc != GB_OK)
            break;
        for (size_t j = 0; j < S; j++) {
            double s = 0.0;
            size_t m = 0;
            for (size_t q = 1; q <= K; q++) {
                m += j;
                if (m >= S)
                    m %= S;
                s += cr[q] * cs[2 * m] - ci[q] * cs[2 * m + 1];
            }
            y[j] = s;
        }
        memcpy(ch->tsa, y, S * sizeof *y);
        if ((rc = gb_orders_execute(o, ch->tsa, ch->orders, NULL)) != GB_OK)
            break;
        ch->index = ch->orders[num->chain->mesh_order];
        /* the model's channel is now in the bench channel's unit */
        const char *unit = exp != NULL ? exp->chain->channels[k].unit : NULL;
        if (unit != NULL) {
            char *u = strdup(unit);
            if (u == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory");
                break;
            }
            free(ch->unit);
            ch->unit = u;
        }
    }
    gb_orders_destroy(o);
    free(amp);
    free(ph);
    free(cr);
    free(ci);
    free(cs);
    free(y);
    return rc;
}
