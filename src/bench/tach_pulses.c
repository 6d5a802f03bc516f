/* A tach channel from a shaft's simulated angle (docs/model.md "The numerical bench"):
 * shared by the numerical bench and the synthetic bench, so that both make their pulses
 * the same way. */
#include "bench/bench_internal.h"

double gb_bench_shaft_sign(const gb_params *p, int gear)
{
    const int cr = p->rotation, ch = p->hand;
    return gear ? (double)(-ch * cr) : (double)cr;
}

void gb_bench_shaft_angle(const gb_params *p, int gear, double *theta, size_t n)
{
    const double sign = gb_bench_shaft_sign(p, gear);
    for (size_t j = 0; j < n; j++)
        theta[j] *= sign;
}

int gb_bench_tach(const gb_params *p, int gear, double *theta, size_t n_theta, double fs,
                  const gb_pulse_synth_options *so, double *out, size_t n)
{
    gb_bench_shaft_angle(p, gear, theta, n_theta);
    return gb_pulse_synthesize(theta, n_theta, fs, out, n, fs, so, NULL, NULL);
}
