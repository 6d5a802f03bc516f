/* Benchmark: mesh stiffness surface evaluations per second on one core (target
 * > 50 M/s), for the shipped surface (or a synthetic 48 x 16 one), with and without
 * derivatives (thread CPU time, best of 7 runs each), at random points and along a slowly moving trajectory like the
 * integrator's (p advancing with the worm angle, delta oscillating).
 * usage: bench_mesh_eval [SURFACE.csv] */
#include "gearbench/error.h"
#include "gearbench/mesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

enum { N = 1 << 16, REPS = 100, TRIALS = 7 };

/* CPU time of this thread: the rate on one core, not diluted by the other processes
 * that share the machine (wall time would count the time the scheduler gives them). */
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double run1(const gb_mesh_surface *s, const double *p, const double *d, int derivs,
                   double *sink)
{
    double acc = 0.0, t0 = now();
    for (int r = 0; r < REPS; r++)
        for (size_t i = 0; i < N; i++) {
            if (derivs) {
                double a, b;
                acc += gb_mesh_surface_eval(s, p[i], d[i], &a, &b);
                acc += 1e-12 * (a + b);
            } else {
                acc += gb_mesh_surface_eval(s, p[i], d[i], NULL, NULL);
            }
        }
    double dt = now() - t0;
    *sink += acc;
    return (double)N * REPS / dt;
}

/* The best of TRIALS runs: the machine is shared, and the best run is the one the
 * other processes disturbed least. */
static double run(const gb_mesh_surface *s, const double *p, const double *d, int derivs,
                  double *sink)
{
    double best = 0.0;
    for (int t = 0; t < TRIALS; t++) {
        double r = run1(s, p, d, derivs, sink);
        best = r > best ? r : best;
    }
    return best;
}

int main(int argc, char **argv)
{
    gb_mesh_surface *s = NULL;
    char path[4096];
    snprintf(path, sizeof path, "%s", argc > 1 ? argv[1] : GB_SOURCE_DIR "/datasets/mesh-stiffness.csv");
    s = gb_mesh_surface_load(path);
    if (s == NULL) {
        fprintf(stderr, "bench_mesh_eval: %s; using a synthetic 48 x 16 surface\n", gb_error_message());
        double pp[48], dd[16], kk[48 * 16];
        for (int i = 0; i < 48; i++)
            pp[i] = i / 48.0;
        for (int j = 0; j < 16; j++)
            dd[j] = 1e-8 * pow(1.25, j);
        for (int i = 0; i < 48; i++)
            for (int j = 0; j < 16; j++)
                kk[i * 16 + j] = (pp[i] < 1.0 / 3 ? 2e8 : 3e8) * sqrt(dd[j] / 1e-8);
        s = gb_mesh_surface_create(pp, 48, dd, 16, kk);
        if (s == NULL)
            return 1;
        snprintf(path, sizeof path, "synthetic 48 x 16");
    }
    size_t np, nd;
    const double *gd;
    gb_mesh_surface_grid(s, &np, &nd, NULL, &gd, NULL);
    double *p = malloc(N * sizeof *p), *d = malloc(N * sizeof *d);
    double *tp = malloc(N * sizeof *tp), *td = malloc(N * sizeof *td);
    if (!p || !d || !tp || !td)
        return 1;
    unsigned long long x = 88172645463325252ULL;
    double dlo = gd[0] * 0.5, dhi = gd[nd - 1] * 1.2;
    for (size_t i = 0; i < N; i++) {
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        p[i] = (double)(x >> 11) / 9007199254740992.0 * 3.0 - 1.0;  /* also outside [0, 1) */
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        d[i] = dlo + (dhi - dlo) * ((double)(x >> 11) / 9007199254740992.0);
        /* trajectory: 1200 rpm worm, 25.6 kHz output, delta oscillating about the middle */
        tp[i] = (double)i * 20.0 / 25600.0 * 10.0;
        td[i] = 0.5 * (gd[0] + gd[nd - 1]) * (1.0 + 0.3 * sin(2 * M_PI * tp[i]));
    }
    double sink = 0.0;
    run(s, p, d, 0, &sink); /* warm-up */
    double r0 = run(s, p, d, 0, &sink), r1 = run(s, p, d, 1, &sink);
    double r2 = run(s, tp, td, 0, &sink), r3 = run(s, tp, td, 1, &sink);
    printf("mesh surface %s (%zu x %zu)\n", path, np, nd);
    printf("random points:      %7.1f M evals/s (value), %7.1f M evals/s (value + 2 derivatives)\n",
           r0 / 1e6, r1 / 1e6);
    printf("trajectory:         %7.1f M evals/s (value), %7.1f M evals/s (value + 2 derivatives)\n",
           r2 / 1e6, r3 / 1e6);
    double worst = fmin(fmin(r0, r1), fmin(r2, r3));
    printf("target > 50 M evals/s on one core: %s (slowest %.1f M/s)  [checksum %.6g]\n",
           worst > 50e6 ? "met" : "NOT MET", worst / 1e6, sink);
    gb_mesh_surface_destroy(s);
    free(p); free(d); free(tp); free(td);
    return 0;   /* a report, not a test: the figures depend on the machine and its load */
}
