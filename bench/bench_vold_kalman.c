/* bench_vold_kalman: the Vold-Kalman filter of three orders (1, 2, 3.57) on 60 s at
 * 25.6 kHz of a 300 -> 3000 rpm run-up (target: under 1 s, plan + one signal), and
 * `gearbench ordertrack`'s library run (gb_ordertrack_run, computed order tracking and
 * Vold-Kalman) on a 60 s run-up recording of one tach and six accelerometers, one and
 * all threads. Figures printed next to their targets; the amplitude recovered is
 * printed too, so that a fast wrong answer shows. */
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/ordertrack.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#include "bench_clock.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0
#define DUR 60.0
#define RPM0 300.0
#define RPM1 3000.0

/* user and system CPU seconds of the process so far */
static void cpu_split(double *user, double *sys)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    *user = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec;
    *sys = (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static double theta_of(double t)
{
    const double f0 = RPM0 / 60.0, f1 = RPM1 / 60.0;
    return 2.0 * M_PI * (f0 * t + 0.5 * (f1 - f0) / DUR * t * t);
}

static const double ORD[3] = { 1.0, 2.0, 3.57 }, AMP[3] = { 1.0, 0.5, 0.25 };

static int bench_vk(int p, double bw)
{
    const size_t n = (size_t)(DUR * FS);
    double *th[3], *y = malloc(n * sizeof *y), *amp[3];
    for (int k = 0; k < 3; k++) {
        th[k] = malloc(n * sizeof *th[k]);
        amp[k] = malloc(n * sizeof *amp[k]);
    }
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS, a = theta_of(t), v = 0.0;
        for (int k = 0; k < 3; k++) {
            th[k][i] = ORD[k] * a;
            v += AMP[k] * cos(th[k][i] + 0.3 * k);
        }
        y[i] = v;
    }
    gb_vk_options o;
    gb_vk_options_init(&o);
    o.bandwidth = bw;
    o.filter_order = p;
    double u0, s0, u2, s2;
    cpu_split(&u0, &s0);
    double t0 = now(), c0 = cpu_seconds();
    gb_vold_kalman *vk = gb_vold_kalman_create((const double *const *)th, 3, n, FS, &o);
    double t1 = now();
    if (vk == NULL) {
        fprintf(stderr, "bench_vold_kalman: %s\n", gb_error_message());
        return 1;
    }
    if (gb_vold_kalman_execute(vk, y, NULL, amp, NULL, NULL) != GB_OK) {
        fprintf(stderr, "bench_vold_kalman: %s\n", gb_error_message());
        return 1;
    }
    double t2 = now(), c2 = cpu_seconds();
    cpu_split(&u2, &s2);
    double worst = 0.0;
    for (int k = 0; k < 3; k++)
        for (size_t i = n / 10; i < n - n / 10; i++)
            worst = fmax(worst, fabs(amp[k][i] / AMP[k] - 1.0));
    printf("Vold-Kalman, 3 orders (1, 2, 3.57), 60 s at 25.6 kHz (%zu samples), %g Hz, p = %d:\n", n, bw, p);
    printf("  plan (phasors + factor)   %7.3f s\n", t1 - t0);
    printf("  one signal (solve)        %7.3f s\n", t2 - t1);
    printf("  total                      %7.3f s wall, %7.3f s CPU (user %.3f, system %.3f: first touch of "
           "the factor's pages)\n", t2 - t0, c2 - c0, u2 - u0, s2 - s0);
    printf("  target < 1 s: %s (wall), %s (CPU)\n", t2 - t0 < 1.0 ? "met" : "NOT met",
           c2 - c0 < 1.0 ? "met" : "NOT met");
    printf("  worst amplitude error over the middle 80 %%: %.2e (of the amplitude)\n", worst);
    gb_vold_kalman_destroy(vk);
    for (int k = 0; k < 3; k++) {
        free(th[k]);
        free(amp[k]);
    }
    free(y);
    return 0;
}

/* one 25 ppr tach and six accelerometers of orders 1, 2, 3.57 */
static gb_recording *make_recording(void)
{
    const size_t n = (size_t)(DUR * FS);
    const double theta_rate = 5000.0;
    const size_t nth = (size_t)(DUR * theta_rate) + 10;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    for (size_t k = 0; k < nth; k++)
        th[k] = theta_of((double)k / theta_rate);
    gb_recording *rec = gb_recording_create();
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    if (gb_pulse_synthesize(th, nth, theta_rate, x, n, FS, &so, NULL, NULL) != GB_OK)
        return NULL;
    gb_recording_add(rec, "tach", "V", FS, x, n);
    gb_recording_set_ppr(rec, 0, 25);
    for (int c = 0; c < 6; c++) {
        for (size_t i = 0; i < n; i++) {
            double a = theta_of((double)i / FS), v = 0.0;
            for (int k = 0; k < 3; k++)
                v += AMP[k] * (1.0 + 0.1 * c) * cos(ORD[k] * a + 0.3 * k + c);
            x[i] = v;
        }
        char name[16];
        snprintf(name, sizeof name, "acc%d", c);
        gb_recording_add(rec, name, "m/s2", FS, x, n);
    }
    free(th);
    free(x);
    return rec;
}

static int bench_run(gb_recording *rec, gb_ordertrack_method method, int threads)
{
    gb_ordertrack_options o;
    gb_ordertrack_options_init(&o);
    o.chain.tach = "tach";
    o.orders = ORD;
    o.n_orders = 3;
    o.method = method;
    o.threads = threads;
    double t0 = now(), c0 = cpu_seconds();
    gb_ordertrack_result *res = gb_ordertrack_run(rec, &o);
    double t1 = now(), c1 = cpu_seconds();
    if (res == NULL) {
        fprintf(stderr, "bench_vold_kalman: %s\n", gb_error_message());
        return 1;
    }
    const double per = (c1 - c0) / (double)res->n_channels;
    printf("  %-3s %d thread%s  %7.3f s wall, %7.3f s CPU, %.3f s CPU per channel (%zu channels, %zu points "
           "each)  target < 1 s per channel: %s\n", method == GB_ORDERTRACK_VK ? "vk" : "cot", threads,
           threads == 1 ? " " : "s", t1 - t0, c1 - c0, per, res->n_channels, res->channels[0].n_points,
           per < 1.0 ? "met" : "NOT met");
    gb_ordertrack_result_destroy(res);
    return 0;
}

int main(int argc, char **argv)
{
    int p = argc > 1 ? atoi(argv[1]) : 1;
    double bw = argc > 2 ? atof(argv[2]) : 2.0;
    if (bench_vk(p, bw) != 0)
        return 1;
    if (argc > 3)
        return 0;
    gb_recording *rec = make_recording();
    if (rec == NULL) {
        fprintf(stderr, "bench_vold_kalman: %s\n", gb_error_message());
        return 1;
    }
    const int all = omp_get_max_threads();
    printf("gb_ordertrack_run, 60 s run-up 300 -> 3000 rpm, 25 ppr tach + 6 channels at 25.6 kHz, orders "
           "1, 2, 3.57 (vk: 2 Hz, p = 1; the issue sets no target: ours is 1 s of CPU per channel, 60x real "
           "time):\n");
    int rc = 0;
    rc |= bench_run(rec, GB_ORDERTRACK_COT, 1);
    rc |= bench_run(rec, GB_ORDERTRACK_COT, all);
    rc |= bench_run(rec, GB_ORDERTRACK_VK, 1);
    rc |= bench_run(rec, GB_ORDERTRACK_VK, all);
    gb_recording_destroy(rec);
    return rc;
}
