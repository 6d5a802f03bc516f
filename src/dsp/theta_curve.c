/* Shared numerics of the tach files: Bessel series for the Kaiser window, the cubic
 * Hermite reading of a sampled angle theta[k] and its inversion t(theta) (docs/tach.md angle
 * channels, docs/model.md numerical bench pulse synthesis). */
#include "tach_internal.h"

#include "gearbench/error.h"

#include <math.h>

double gb_bessel_i0(double x)
{
    double q = 0.25 * x * x, term = 1.0, sum = 1.0;
    for (int k = 1; k < 500; k++) {
        term *= q / ((double)k * (double)k);
        sum += term;
        if (term < 1e-17 * sum)
            break;
    }
    return sum;
}

double gb_kaiser(double tau, double half_width, double beta)
{
    double r = tau / half_width;
    if (r <= -1.0 || r >= 1.0)
        return 0.0;
    return gb_bessel_i0(beta * sqrt(1.0 - r * r)) / gb_bessel_i0(beta);
}

double gb_sinc(double x)
{
    if (fabs(x) < 1e-12)
        return 1.0;
    return sin(M_PI * x) / (M_PI * x);
}

double gb_bessel_i1_over_x(double x)
{
    /* I1(x)/x = 1/2 sum (x^2/4)^k / (k! (k+1)!): finite at x = 0, where the Kaiser
     * window's derivative needs it */
    double q = 0.25 * x * x, term = 0.5, sum = 0.5;
    for (int k = 1; k < 500; k++) {
        term *= q / ((double)k * (double)(k + 1));
        sum += term;
        if (term < 1e-17 * sum)
            break;
    }
    return sum;
}

/* sample i of the record (the window holds it) */
static inline double Y(const gb_theta_curve *c, size_t i)
{
    return c->y[i - c->off];
}

double gb_theta_curve_slope(const gb_theta_curve *c, size_t i)
{
    size_t n = c->n;
    if (n == 2)
        return (Y(c, 1) - Y(c, 0)) * c->rate;
    if (i >= 2 && i + 2 < n)
        return (-Y(c, i + 2) + 8.0 * (Y(c, i + 1) - Y(c, i - 1)) + Y(c, i - 2)) * c->rate / 12.0;
    if (i >= 1 && i + 1 < n)
        return 0.5 * (Y(c, i + 1) - Y(c, i - 1)) * c->rate;
    if (i == 0)
        return 0.5 * (-3.0 * Y(c, 0) + 4.0 * Y(c, 1) - Y(c, 2)) * c->rate;
    return 0.5 * (3.0 * Y(c, n - 1) - 4.0 * Y(c, n - 2) + Y(c, n - 3)) * c->rate;
}

int gb_theta_curve_init(gb_theta_curve *c, const double *y, size_t n, double rate)
{
    if (y == NULL || n < 2 || !(rate > 0.0) || !isfinite(rate))
        return gb_error_set(GB_EINVAL, "an angle record needs >= 2 samples and a rate > 0");
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(y[i]))
            return gb_error_set(GB_EDATA, "angle is not finite at sample %zu", i);
        if (i > 0 && y[i] < y[i - 1])
            return gb_error_set(GB_EDATA, "angle decreases at sample %zu (t = %.9g s): "
                                "the shaft must turn one way", i, (double)i / rate);
    }
    double span_t = (double)(n - 1) / rate;
    double mean = (y[n - 1] - y[0]) / span_t;
    if (!(mean > 0.0))
        return gb_error_set(GB_EDATA, "angle does not advance over the record");
    c->y = y;
    c->off = 0;
    c->n = n;
    c->rate = rate;
    c->y_first = y[0];
    c->y_last = y[n - 1];
    c->slope0 = gb_theta_curve_slope(c, 0);
    c->slope1 = gb_theta_curve_slope(c, n - 1);
    /* a shaft starting or ending at rest: extend with the mean speed instead */
    if (!(c->slope0 > 0.0))
        c->slope0 = mean;
    if (!(c->slope1 > 0.0))
        c->slope1 = mean;
    return GB_OK;
}

/* Hermite basis in the sample's unit interval: p(u) - y_i for slopes m0, m1 per sample */
static double hermite_rise(double u, double dy, double m0, double m1, double *dp)
{
    double u2 = u * u, u3 = u2 * u;
    if (dp != NULL)
        *dp = m0 * (1.0 - 4.0 * u + 3.0 * u2) + dy * (6.0 * u - 6.0 * u2) + m1 * (3.0 * u2 - 2.0 * u);
    return m0 * (u - 2.0 * u2 + u3) + dy * (3.0 * u2 - 2.0 * u3) + m1 * (u3 - u2);
}

double gb_theta_curve_eval(const gb_theta_curve *c, double t)
{
    double end = (double)(c->n - 1) / c->rate;
    if (t <= 0.0)
        return c->y_first + c->slope0 * t;
    if (t >= end)
        return c->y_last + c->slope1 * (t - end);
    double s = t * c->rate;
    size_t i = (size_t)s;
    if (i > c->n - 2)
        i = c->n - 2;
    double u = s - (double)i;
    double m0 = gb_theta_curve_slope(c, i) / c->rate, m1 = gb_theta_curve_slope(c, i + 1) / c->rate;
    return Y(c, i) + hermite_rise(u, Y(c, i + 1) - Y(c, i), m0, m1, NULL);
}

double gb_theta_curve_invert(const gb_theta_curve *c, double target, size_t *cursor)
{
    size_t n = c->n;
    double end = (double)(n - 1) / c->rate;
    if (target <= c->y_first)
        return (target - c->y_first) / c->slope0;
    if (target > c->y_last)
        return end + (target - c->y_last) / c->slope1;
    size_t i = *cursor;
    if (i > n - 2)
        i = n - 2;
    while (i > 0 && Y(c, i) >= target)
        i--;
    while (i < n - 2 && Y(c, i + 1) < target)
        i++;
    *cursor = i;
    /* now y[i] < target <= y[i+1]: the root is bracketed in u in (0, 1] */
    double dy = Y(c, i + 1) - Y(c, i), d = target - Y(c, i);
    double m0 = gb_theta_curve_slope(c, i) / c->rate, m1 = gb_theta_curve_slope(c, i + 1) / c->rate;
    double lo = 0.0, hi = 1.0, u = d / dy;
    for (int it = 0; it < 60; it++) {
        double dp, f = hermite_rise(u, dy, m0, m1, &dp) - d;
        if (f == 0.0)
            break;
        if (f < 0.0)
            lo = u;
        else
            hi = u;
        double next = (dp > 0.0) ? u - f / dp : -1.0;
        if (!(next > lo && next < hi))
            next = 0.5 * (lo + hi);
        if (fabs(next - u) < 1e-15) {
            u = next;
            break;
        }
        u = next;
        if (hi - lo < 1e-15)
            break;
    }
    return ((double)i + u) / c->rate;
}
