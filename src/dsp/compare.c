/* Normalisation and the two validation checks of the paper (docs/angle.md, docs/validate.md, paper
 * Fig. 13): check 1 compares the shapes of an experimental and a numerical TSA after
 * normalising each and aligning them by the circular shift of maximum correlation;
 * check 2 compares two series of mesh-order indices, each normalised by its maximum. */
#include "gearbench/dsp.h"
#include "gearbench/error.h"

#include <fftw3.h>

#include "fftw_plan.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int gb_normalize_max(const double *x, size_t n, double *out)
{
    if (x == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "cannot normalise: NULL argument");
    if (n == 0)
        return gb_error_set(GB_EINVAL, "cannot normalise: no values");
    double peak = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            return gb_error_set(GB_EDATA, "cannot normalise: value %zu is not finite", i);
        if (fabs(x[i]) > peak)
            peak = fabs(x[i]);
    }
    if (peak == 0.0)
        return gb_error_set(GB_EDATA, "cannot normalise: every value is zero");
    for (size_t i = 0; i < n; i++)
        out[i] = x[i] / peak;
    return GB_OK;
}

/* zero mean, unit peak |.|; GB_EDATA for a constant or non-finite series */
static int zero_mean_unit_peak(const double *x, size_t n, double *out, const char *what)
{
    double mean = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            return gb_error_set(GB_EDATA, "shape compare: the %s TSA has %s at sample %zu", what,
                                isnan(x[i]) ? "NaN" : "Inf", i);
        mean += x[i];
    }
    mean /= (double)n;
    double peak = 0.0;
    for (size_t i = 0; i < n; i++) {
        out[i] = x[i] - mean;
        if (fabs(out[i]) > peak)
            peak = fabs(out[i]);
    }
    /* a constant within rounding has no shape to compare */
    if (!(peak > 1e-14 * fabs(mean)) || peak == 0.0)
        return gb_error_set(GB_EDATA, "shape compare: the %s TSA is constant", what);
    for (size_t i = 0; i < n; i++)
        out[i] /= peak;
    return GB_OK;
}

double gb_shift_refine(const double *cross, size_t K, size_t S, double tau0)
{
    double tau = tau0;
    for (int it = 0; cross != NULL && S > 0 && it < 8; it++) {
        double d1 = 0.0, d2 = 0.0;
        for (size_t k = 1; k <= K; k++) {
            double w = 2.0 * M_PI * (double)k / (double)S, cs = cos(w * tau), sn = sin(w * tau);
            double pr = cross[2 * (k - 1)], pi = cross[2 * (k - 1) + 1];
            double re = pr * cs - pi * sn, imv = pr * sn + pi * cs;
            d1 -= w * imv;
            d2 -= w * w * re;
        }
        if (!(d2 < 0.0))
            break;
        double step = -d1 / d2;
        if (step > 1.0)
            step = 1.0;
        if (step < -1.0)
            step = -1.0;
        tau += step;
        if (fabs(step) < 1e-12)
            break;
    }
    return tau;
}

int gb_shape_compare(const double *exp, const double *num, size_t n, gb_shape_metrics *m,
                     double *aligned_num)
{
    if (exp == NULL || num == NULL || m == NULL)
        return gb_error_set(GB_EINVAL, "shape compare: NULL argument");
    if (n < 2 || n > (size_t)INT32_MAX)
        return gb_error_set(GB_EINVAL, "shape compare: length %zu is not in [2, 2^31)", n);
    size_t nc = n / 2 + 1;
    double *e = fftw_malloc(n * sizeof *e);
    double *u = fftw_malloc(n * sizeof *u);
    double *c = fftw_malloc(n * sizeof *c);
    fftw_complex *E = fftw_malloc(nc * sizeof *E);
    fftw_complex *U = fftw_malloc(nc * sizeof *U);
    fftw_complex *P = fftw_malloc(nc * sizeof *P);
    fftw_plan fwd = NULL, inv = NULL;
    int rc = GB_OK;
    if (e == NULL || u == NULL || c == NULL || E == NULL || U == NULL || P == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    if ((rc = zero_mean_unit_peak(exp, n, e, "experimental")) != GB_OK ||
        (rc = zero_mean_unit_peak(num, n, u, "numerical")) != GB_OK)
        goto done;
    fwd = gb_fftw_plan_r2c((int)n, c, E);
    inv = gb_fftw_plan_c2r((int)n, U, c);
    if (fwd == NULL || inv == NULL) {
        rc = gb_error_set(GB_ENOMEM, "shape compare: cannot plan an FFT of %zu points", n);
        goto done;
    }
    fftw_execute_dft_r2c(fwd, e, E);
    fftw_execute_dft_r2c(fwd, u, U);
    /* c[s] = sum_j e[j] u[(j - s) mod n]: the DFT of e correlated with u is E conj(U) */
    for (size_t k = 0; k < nc; k++) {
        double re = E[k][0] * U[k][0] + E[k][1] * U[k][1];
        double im = E[k][1] * U[k][0] - E[k][0] * U[k][1];
        P[k][0] = re;
        P[k][1] = im;
    }
    /* The continuous maximum. The correlation on a grid of 1/UP sample (the cross
     * spectrum zero-padded to UP n points: with orders near n/2 the best whole sample can
     * sit next to another local maximum than the best continuous one), then Newton
     * (gb_shift_refine, on the orders 1..(n-1)/2) from each of its CANDIDATES highest
     * local maxima, and the largest C(tau) taken; among equal maxima (a shape periodic
     * within the revolution) the smallest |shift|, so that the answer does not hang on
     * rounding. */
    enum { UP = 8, CANDIDATES = 8 };
    const size_t nf = (size_t)UP * n, nfc = nf / 2 + 1;
    fftw_complex *Pz = nf <= (size_t)INT32_MAX ? fftw_malloc(nfc * sizeof *Pz) : NULL;
    double *cz = Pz != NULL ? fftw_malloc(nf * sizeof *cz) : NULL;
    fftw_plan up = cz != NULL ? gb_fftw_plan_c2r((int)nf, Pz, cz) : NULL;
    if (up == NULL) {
        fftw_free(Pz);
        fftw_free(cz);
        rc = gb_error_set(GB_ENOMEM, "shape compare: cannot plan an FFT of %zu points", nf);
        goto done;
    }
    memset(Pz, 0, nfc * sizeof *Pz);
    for (size_t k = 0; k < nc; k++) {
        const double h = 2 * k == n ? 0.5 : 1.0;   /* an even n's n/2 line: half on each side */
        Pz[k][0] = h * P[k][0];
        Pz[k][1] = 2 * k == n ? 0.0 : P[k][1];
    }
    fftw_execute_dft_c2r(up, Pz, cz);
    size_t cand[CANDIDATES], nk = 0;
    for (size_t s = 0; s < nf; s++) {
        if (cz[s] < cz[(s + nf - 1) % nf] || cz[s] < cz[(s + 1) % nf])
            continue;
        if (nk == CANDIDATES && cz[s] <= cz[cand[CANDIDATES - 1]])
            continue;
        size_t at = nk < CANDIDATES ? nk++ : CANDIDATES - 1;
        while (at > 0 && cz[cand[at - 1]] < cz[s]) {
            cand[at] = cand[at - 1];
            at--;
        }
        cand[at] = s;
    }
    gb_fftw_destroy(up);
    fftw_free(Pz);
    fftw_free(cz);
    const size_t K = (n - 1) / 2;
    const double *cross = (const double *)(P + 1);
    double tau = 0.0, cbest = -INFINITY, best_mag = INFINITY;
    for (size_t q = 0; q < nk; q++) {
        double t = gb_shift_refine(cross, K, n, (double)cand[q] / UP);
        t = fmod(t, (double)n);
        if (t < 0.0)
            t += (double)n;
        double cv = 0.0;
        for (size_t k = 1; k <= K; k++) {
            double w = 2.0 * M_PI * (double)k / (double)n;
            cv += cross[2 * (k - 1)] * cos(w * t) - cross[2 * (k - 1) + 1] * sin(w * t);
        }
        double mag = t <= 0.5 * (double)n ? t : (double)n - t;
        const double tol = 1e-9 * fabs(cbest);
        if (cv > cbest + tol || (cv >= cbest - tol && mag < best_mag)) {
            cbest = fmax(cbest, cv);
            tau = t;
            best_mag = mag;
        }
    }

    /* num shifted by tau: aligned[j] = num(j - tau), band-limited (each order k times
     * e^{-i 2 pi k tau / n}; for an even n the n/2 line by its real part, cos(pi tau)) */
    for (size_t k = 0; k < nc; k++) {
        double w = 2.0 * M_PI * (double)k / (double)n, cs = cos(w * tau), sn = sin(w * tau);
        double ur = U[k][0], ui = U[k][1];
        if (2 * k == n) {
            U[k][0] = ur * cs;
            U[k][1] = 0.0;
        } else {
            U[k][0] = ur * cs + ui * sn;
            U[k][1] = ui * cs - ur * sn;
        }
    }
    fftw_execute_dft_c2r(inv, U, c);
    double se = 0.0, sa = 0.0;
    for (size_t j = 0; j < n; j++) {
        c[j] /= (double)n;
        se += e[j];
        sa += c[j];
    }
    double me = se / (double)n, ma = sa / (double)n;
    double sxy = 0.0, sxx = 0.0, syy = 0.0, sd = 0.0, emax = -INFINITY, emin = INFINITY;
    for (size_t j = 0; j < n; j++) {
        double de = e[j] - me, da = c[j] - ma, diff = e[j] - c[j];
        sxy += de * da;
        sxx += de * de;
        syy += da * da;
        sd += diff * diff;
        if (e[j] > emax) emax = e[j];
        if (e[j] < emin) emin = e[j];
    }
    m->correlation = sxy / sqrt(sxx * syy);
    m->nrmse = sqrt(sd / (double)n) / (emax - emin);
    size_t whole = (size_t)llround(tau);
    m->shift_samples = whole >= n ? whole - n : whole;
    double deg = 360.0 * tau / (double)n;
    if (deg > 180.0)
        deg -= 360.0;
    m->shift_deg = deg;
    if (aligned_num != NULL)
        memcpy(aligned_num, c, n * sizeof *c);
done:
    if (fwd != NULL)
        gb_fftw_destroy(fwd);
    if (inv != NULL)
        gb_fftw_destroy(inv);
    fftw_free(e);
    fftw_free(u);
    fftw_free(c);
    fftw_free(E);
    fftw_free(U);
    fftw_free(P);
    return rc;
}

/* successive changes smaller than this (normalised units) count as no change */
#define TREND_FLAT 1e-12

static int sign_of(double d)
{
    return d > TREND_FLAT ? 1 : (d < -TREND_FLAT ? -1 : 0);
}

int gb_trend_compare(const double *exp, const double *num, size_t n, gb_trend_metrics *m)
{
    if (exp == NULL || num == NULL || m == NULL)
        return gb_error_set(GB_EINVAL, "trend compare: NULL argument");
    if (n == 0 || n > SIZE_MAX / (2 * sizeof(double)))
        return gb_error_set(GB_EINVAL, "trend compare: no values");
    double *en = malloc(2 * n * sizeof *en);
    if (en == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    double *nn = en + n;
    int rc = gb_normalize_max(exp, n, en);
    if (rc != GB_OK) {
        gb_error_prefix("trend compare, experimental series: ");
        free(en);
        return rc;
    }
    rc = gb_normalize_max(num, n, nn);
    if (rc != GB_OK) {
        gb_error_prefix("trend compare, numerical series: ");
        free(en);
        return rc;
    }
    size_t same = 0;
    int er = n > 1, nr = n > 1;
    double maxd = 0.0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs(en[i] - nn[i]);
        if (d > maxd)
            maxd = d;
        if (i == 0)
            continue;
        int se = sign_of(en[i] - en[i - 1]), sn = sign_of(nn[i] - nn[i - 1]);
        same += se == sn;
        er = er && se > 0;
        nr = nr && sn > 0;
    }
    m->agreement = n > 1 ? (double)same / (double)(n - 1) : NAN;
    m->max_difference = maxd;
    m->exp_rising = er;
    m->num_rising = nr;
    free(en);
    return GB_OK;
}
