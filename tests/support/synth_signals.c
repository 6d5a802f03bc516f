/* Generators shared by the tach tests: see synth_signals.h. */
#include "synth_signals.h"

#include "gearbench/error.h"
#include "test_support.h"

#include <math.h>
#include <stdlib.h>

gb_speed_profile gb_profile_steady(double rpm)
{
    gb_speed_profile p = { rpm, 0.0, 1.0, 0.0, 1, 0.0 };
    return p;
}

double gb_profile_theta(const gb_speed_profile *p, double t)
{
    double w0 = p->rpm * 2.0 * M_PI / 60.0;
    double th = p->phase0 + w0 * t;
    if (p->slow_amp != 0.0)
        th += p->slow_amp * w0 / (2.0 * M_PI * p->slow_hz) * (1.0 - cos(2.0 * M_PI * p->slow_hz * t));
    if (p->order_amp != 0.0)
        th += p->order_amp / p->order * (1.0 - cos(p->order * w0 * t));
    return th;
}

double gb_profile_speed(const gb_speed_profile *p, double t)
{
    double w0 = p->rpm * 2.0 * M_PI / 60.0;
    return w0 * (1.0 + p->slow_amp * sin(2.0 * M_PI * p->slow_hz * t) +
                 p->order_amp * sin(p->order * w0 * t));
}

double *gb_profile_sample(const gb_speed_profile *p, size_t n, double rate)
{
    double *th = malloc(n * sizeof *th);
    if (th != NULL)
        for (size_t i = 0; i < n; i++)
            th[i] = gb_profile_theta(p, (double)i / rate);
    return th;
}

double gb_profile_time_at(const gb_speed_profile *p, double target, double t_lo, double t_hi)
{
    for (int it = 0; it < 200 && t_hi - t_lo > 1e-16 * fmax(1.0, fabs(t_hi)); it++) {
        double mid = 0.5 * (t_lo + t_hi);
        if (gb_profile_theta(p, mid) < target)
            t_lo = mid;
        else
            t_hi = mid;
    }
    return 0.5 * (t_lo + t_hi);
}

int gb_test_pulse_train_theta(const double *theta, size_t n, double fs,
                              const gb_pulse_synth_options *so, double noise_v,
                              unsigned long long seed, gb_test_train *out)
{
    out->x = malloc(n * sizeof *out->x);
    out->n = n;
    out->fs = fs;
    out->edges = NULL;
    out->n_edges = 0;
    if (out->x == NULL)
        return GB_ENOMEM;
    int rc = gb_pulse_synthesize(theta, n, fs, out->x, n, fs, so, &out->edges, &out->n_edges);
    if (rc != GB_OK)
        return rc;
    if (noise_v > 0.0) {
        gb_test_rng rng;
        gb_test_rng_seed(&rng, seed);
        for (size_t i = 0; i < n; i++)
            out->x[i] += noise_v * gb_test_rng_normal(&rng);
    }
    return GB_OK;
}

int gb_test_pulse_train(const gb_speed_profile *p, double duration, double fs,
                        const gb_pulse_synth_options *so, double noise_v, unsigned long long seed,
                        gb_test_train *out)
{
    size_t n = (size_t)(duration * fs) + 1;
    double *th = gb_profile_sample(p, n, fs);
    if (th == NULL)
        return GB_ENOMEM;
    int rc = gb_test_pulse_train_theta(th, n, fs, so, noise_v, seed, out);
    free(th);
    return rc;
}

void gb_test_train_free(gb_test_train *tr)
{
    free(tr->x);
    free(tr->edges);
    tr->x = tr->edges = NULL;
}

void gb_test_tape(int ppr, int butt, double butt_error, double random_rms,
                  unsigned long long seed, double *angles)
{
    gb_test_rng rng;
    gb_test_rng_seed(&rng, seed);
    double *w = malloc((size_t)ppr * sizeof *w), total = 0.0;
    for (int j = 0; j < ppr; j++) {
        w[j] = 1.0 + (j == butt ? butt_error : random_rms * gb_test_rng_normal(&rng));
        total += w[j];
    }
    double acc = 0.0;
    for (int j = 0; j < ppr; j++) {
        angles[j] = 2.0 * M_PI * acc / total;
        acc += w[j];
    }
    free(w);
}

double gb_test_rms_about_mean(const double *x, size_t n, double *mean)
{
    double m = 0.0;
    for (size_t i = 0; i < n; i++)
        m += x[i];
    m /= (double)n;
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += (x[i] - m) * (x[i] - m);
    if (mean != NULL)
        *mean = m;
    return sqrt(s / (double)n);
}
