/* src/bench/bench_internal.h — the acquisition pieces the numerical bench (acquire.c) and
 * the synthetic bench (synth_bench.c) share (not public): the tach channels of a shaft
 * from the model's angles, the one place pulses are made from a trajectory. */
#ifndef GB_BENCH_INTERNAL_H
#define GB_BENCH_INTERNAL_H

#include "gearbench/model.h"
#include "gearbench/tach.h"

#include <stddef.h>

/* The factor that turns the model's total angle of a shaft (q[3] worm, q[7] gear) into
 * the angle a tach on it measures, positive along its rotation (model.h): C_R for the
 * worm (gear = 0), -C_H C_R for the gear (gear = 1). */
double gb_bench_shaft_sign(const gb_params *p, int gear);
/* theta[n] (the model's angle of that shaft) turned in place into the measured angle. */
void gb_bench_shaft_angle(const gb_params *p, int gear, double *theta, size_t n);

/* The pulse train of a tach on shaft `gear` (0 worm, 1 gear): theta[n_theta] (the
 * model's angle, uniformly sampled at fs; turned in place into the measured angle with
 * gb_bench_shaft_sign) through gb_pulse_synthesize with `so` into out[n] at fs.
 * gb_pulse_synthesize's errors. */
int gb_bench_tach(const gb_params *p, int gear, double *theta, size_t n_theta, double fs,
                  const gb_pulse_synth_options *so, double *out, size_t n);

#endif
