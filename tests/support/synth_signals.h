/* tests/support/synth_signals — generators shared by the tach tests: an analytic shaft
 * speed profile (steady speed, a slow modulation and one shaft-synchronous order), its
 * sampled angle, band-limited pulse trains with noise (through gb_pulse_synthesize),
 * and zebra tapes with a butt joint and random stripe errors. */
#ifndef GB_SYNTH_SIGNALS_H
#define GB_SYNTH_SIGNALS_H

#include <stddef.h>

#include "gearbench/tach.h"

/* omega(t) = omega0 (1 + slow_amp sin(2 pi slow_hz t) + order_amp sin(order omega0 t)),
 * theta(0) = phase0; omega0 = rpm * 2 pi / 60. */
typedef struct gb_speed_profile {
    double rpm;
    double slow_amp, slow_hz;
    double order_amp;
    int order;
    double phase0;
} gb_speed_profile;

/* A steady profile at rpm. */
gb_speed_profile gb_profile_steady(double rpm);
double gb_profile_theta(const gb_speed_profile *p, double t);   /* rad */
double gb_profile_speed(const gb_speed_profile *p, double t);   /* rad/s */
/* theta at n samples at `rate` from t = 0 (malloc'd). */
double *gb_profile_sample(const gb_speed_profile *p, size_t n, double rate);
/* t in [t_lo, t_hi] with theta(t) = target (theta(t_lo) <= target <= theta(t_hi)),
 * by bisection on the analytic angle: independent of the library's inversion. */
double gb_profile_time_at(const gb_speed_profile *p, double target, double t_lo, double t_hi);

/* A synthesised pulse train: x[n] at fs, exact rising edges[n_edges]. */
typedef struct gb_test_train {
    double *x;
    size_t n;
    double fs;
    double *edges;
    size_t n_edges;
} gb_test_train;

/* duration s of pulses from profile p through gb_pulse_synthesize(so) with theta sampled
 * at fs, plus white Gaussian noise of noise_v V rms (seeded). GB_OK or the library's code. */
int gb_test_pulse_train(const gb_speed_profile *p, double duration, double fs,
                        const gb_pulse_synth_options *so, double noise_v, unsigned long long seed,
                        gb_test_train *out);
/* The same from a sampled angle theta[n] at fs (any shaft motion). */
int gb_test_pulse_train_theta(const double *theta, size_t n, double fs,
                              const gb_pulse_synth_options *so, double noise_v,
                              unsigned long long seed, gb_test_train *out);
void gb_test_train_free(gb_test_train *tr);

/* Stripe angles[ppr] of a tape whose stripe `butt` is butt_error (e.g. -0.03) off its
 * nominal width, the others off by Gaussian random_rms, renormalised to one revolution;
 * angles[0] = 0. */
void gb_test_tape(int ppr, int butt, double butt_error, double random_rms,
                  unsigned long long seed, double *angles);

/* rms of x[n] about its mean, and the mean. */
double gb_test_rms_about_mean(const double *x, size_t n, double *mean);

#endif
