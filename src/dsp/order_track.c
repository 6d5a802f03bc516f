/* Computed order tracking (docs/ordertrack.md "Computed order tracking"): the amplitude
 * and phase of chosen orders, integer or fractional, window by window over an
 * angle-domain signal: the periodic-Hann-windowed DFT of W whole revolutions evaluated
 * at the exact order k of the window's samples less their mean,
 * X = sum w_n (y_n - mean) exp(-i k theta_n), A = 4 |X| / N, phi = arg X; orders k < 2/W
 * (inside the window's main lobe around 0) are refused. */
#include "gearbench/ordertrack.h"
#include "gearbench/error.h"

#include "dsp_internal.h"

#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#define COT_MAX_WINDOW_REVS 65536u

void gb_cot_options_init(gb_cot_options *opt)
{
    if (opt == NULL)
        return;
    opt->window_revs = 8;
    opt->hop_revs = 4;
}

static int check_options(const gb_cot_options *opt)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "order tracking: no options");
    if (opt->window_revs < 1 || opt->window_revs > COT_MAX_WINDOW_REVS)
        return gb_error_set(GB_EINVAL, "order tracking: a window of %zu revolutions is not in [1, %u]",
                            opt->window_revs, COT_MAX_WINDOW_REVS);
    if (opt->hop_revs < 1 || opt->hop_revs > opt->window_revs)
        return gb_error_set(GB_EINVAL, "order tracking: a hop of %zu revolutions is not in [1, %zu] "
                            "(the window)", opt->hop_revs, opt->window_revs);
    return GB_OK;
}

int gb_cot_window_count(size_t revolutions, const gb_cot_options *opt, size_t *n_windows)
{
    if (n_windows == NULL)
        return gb_error_set(GB_EINVAL, "order tracking: no output");
    *n_windows = 0;
    int rc = check_options(opt);
    if (rc != GB_OK)
        return rc;
    if (revolutions >= opt->window_revs)
        *n_windows = (revolutions - opt->window_revs) / opt->hop_revs + 1;
    return GB_OK;
}

static int check_sizes(size_t revolutions, size_t S, const gb_cot_options *opt, size_t *nw)
{
    int rc = gb_cot_window_count(revolutions, opt, nw);
    if (rc != GB_OK)
        return rc;
    if (S < 4 || S % 2 != 0 || S > (1u << 24))
        return gb_error_set(GB_EINVAL, "order tracking: samples per revolution must be even, in [4, 2^24], "
                            "not %zu", S);
    if (revolutions > SIZE_MAX / S)
        return gb_error_set(GB_EINVAL, "order tracking: %zu revolutions of %zu samples overflow", revolutions, S);
    if (*nw == 0)
        return gb_error_set(GB_EINVAL, "order tracking: %zu revolutions do not hold one window of %zu",
                            revolutions, opt->window_revs);
    return GB_OK;
}

int gb_cot_track(const double *y, size_t revolutions, size_t S, const double *orders, size_t n_orders,
                 const gb_cot_options *opt, double *amplitude, double *phase)
{
    size_t nw = 0;
    int rc = check_sizes(revolutions, S, opt, &nw);
    if (rc != GB_OK)
        return rc;
    if (y == NULL || orders == NULL || amplitude == NULL || n_orders == 0)
        return gb_error_set(GB_EINVAL, "order tracking: NULL signal, orders or output, or no order");
    for (size_t j = 0; j < n_orders; j++)
        if (!(orders[j] > 0.0) || !(orders[j] < (double)(S / 2)))
            return gb_error_set(GB_EINVAL, "order tracking: order %g is not in (0, S/2 = %zu) (the angle "
                                "domain holds S/2 orders at S samples per revolution)", orders[j], S / 2);
    /* the Hann window's main lobe around order 0 spans 2/W orders: an order inside it reads
     * the window's slow drift (its mean is removed, below) instead of itself */
    for (size_t j = 0; j < n_orders; j++)
        if (orders[j] * (double)opt->window_revs < 2.0)
            return gb_error_set(GB_EINVAL, "order tracking: order %g lies within the Hann window's main "
                                "lobe around order 0 for windows of %zu revolution%s (orders below 2/W = "
                                "%g read the signal's slow drift): give --window-revs %.0f or more",
                                orders[j], opt->window_revs, opt->window_revs == 1 ? "" : "s",
                                2.0 / (double)opt->window_revs, ceil(2.0 / orders[j]));
    const size_t total = revolutions * S;
    size_t bad = gb_first_nonfinite(y, total);
    if (bad < total)
        return gb_error_set(GB_EDATA, "order tracking: the signal has NaN/Inf at angle sample %zu", bad);
    const size_t N = opt->window_revs * S, hop = opt->hop_revs * S;
    /* per order, the window times the phasor of the window's own angles, w_n e^{-i k 2 pi n / S};
     * each window's start angle is a factor of its own (exact for fractional orders) */
    double *wr = malloc(2 * N * sizeof *wr), *wi = wr + N;
    if (wr == NULL)
        return gb_error_set(GB_ENOMEM, "order tracking: out of memory (%zu weights)", N);
    const double step = 2.0 * M_PI / (double)S;
    /* each window's mean (over its whole revolutions: no integer order contributes to it),
     * removed before the DFT, so that a signal's constant part never leaks into the order */
    double *mean = malloc(nw * sizeof *mean);
    if (mean == NULL) {
        free(wr);
        return gb_error_set(GB_ENOMEM, "order tracking: out of memory (%zu windows)", nw);
    }
    for (size_t w = 0; w < nw; w++) {
        const double *x = y + w * hop;
        double sum = 0.0;
        for (size_t n = 0; n < N; n++)
            sum += x[n];
        mean[w] = sum / (double)N;
    }
    for (size_t j = 0; j < n_orders; j++) {
        const double k = orders[j];
        double swr = 0.0, swi = 0.0;   /* the weights' own sums: the DFT of a constant 1 */
        for (size_t n = 0; n < N; n++) {
            const double w = 0.5 * (1.0 - cos(2.0 * M_PI * (double)n / (double)N));
            /* k theta reduced per whole revolution for integer parts: the angle itself is
             * exact enough (n < 2^24 * 65536 stays well inside double's integers) */
            const double a = k * step * (double)n;
            wr[n] = w * cos(a);
            wi[n] = -w * sin(a);
            swr += wr[n];
            swi += wi[n];
        }
        for (size_t w = 0; w < nw; w++) {
            const double *x = y + w * hop;
            double sr = 0.0, si = 0.0;
            for (size_t n = 0; n < N; n++) {
                sr += x[n] * wr[n];
                si += x[n] * wi[n];
            }
            sr -= mean[w] * swr;
            si -= mean[w] * swi;
            /* the window's first angle: theta_{i0} = 2 pi i0 / S, with i0 = w hop; its
             * phase k theta_{i0} taken modulo 2 pi on the whole revolutions first */
            const double revs = (double)(w * opt->hop_revs);
            const double turns = k * revs - floor(k * revs);
            const double a0 = 2.0 * M_PI * turns;
            const double complex X = (sr + I * si) * (cos(a0) - I * sin(a0));
            amplitude[w * n_orders + j] = 4.0 * cabs(X) / (double)N;
            if (phase != NULL)
                phase[w * n_orders + j] = carg(X);
        }
    }
    free(wr);
    free(mean);
    return GB_OK;
}

int gb_cot_window_times(const double *t_query, size_t revolutions, size_t S, const gb_cot_options *opt,
                        double *time_s, double *rpm)
{
    size_t nw = 0;
    int rc = check_sizes(revolutions, S, opt, &nw);
    if (rc != GB_OK)
        return rc;
    if (t_query == NULL)
        return gb_error_set(GB_EINVAL, "order tracking: no grid times");
    const size_t N = opt->window_revs * S, hop = opt->hop_revs * S;
    for (size_t w = 0; w < nw; w++) {
        const double *t = t_query + w * hop;
        const double dt = t[N - 1] - t[0];
        if (!(dt > 0.0) || !isfinite(dt))
            return gb_error_set(GB_EINVAL, "order tracking: the grid's times do not ascend over window %zu", w);
        /* the centre sample exists for every window but the last of a record that ends
         * exactly there: N / 2 < N always */
        if (time_s != NULL)
            time_s[w] = t[N / 2];
        /* the speed there: over the revolution centred on it (the tach's edge errors
         * averaged over a revolution, the speed law's curvature negligible over it) */
        const size_t h = opt->window_revs >= 2 ? S / 2 : S / 2 - 1;
        const double dc = t[N / 2 + h] - t[N / 2 - h];
        if (!(dc > 0.0))
            return gb_error_set(GB_EINVAL, "order tracking: the grid's times do not ascend in window %zu", w);
        if (rpm != NULL)
            rpm[w] = 60.0 * (double)(2 * h) / ((double)S * dc);
    }
    return GB_OK;
}
