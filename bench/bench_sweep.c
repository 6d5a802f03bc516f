/* bench_sweep: the paper's Table 9 friction sweep (mu = 0, 0.02, 0.05, 0.07, 0.1) at
 * 1800 rpm and 8 N m on the shipped parameters (1 s recorded after 0.1 s settling,
 * the shipped integrator (radau5) and mesh-stiffness surface), run through gb_sweep_run on 1 and on 2
 * threads: points per second, the parallel speed-up, and a check that both runs give
 * the same numbers bit for bit. Prints the friction-x and y means and harmonics that
 * the paper's Figs. 28-29 plot. Usage: bench_sweep [duration_s] [repeats]. */
#include "gearbench/error.h"
#include "gearbench/insights.h"
#include "gearbench/model.h"
#include "gearbench/results.h"

#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "bench_clock.h"


int main(int argc, char **argv)
{
    double duration = argc > 1 ? atof(argv[1]) : 1.0;
    int repeats = argc > 2 ? atoi(argv[2]) : 2;
    if (!(duration > 0.0) || repeats < 1) {
        fprintf(stderr, "usage: bench_sweep [duration_s > 0] [repeats >= 1]\n");
        return 64;
    }
    char path[GB_PATH_MAX];
    gb_params p;
    gb_params_init(&p);
    if (gb_params_default_path(path, sizeof path) != GB_OK || gb_params_load(&p, path) != GB_OK) {
        fprintf(stderr, "bench_sweep: %s\n", gb_error_message());
        return 66;
    }
    p.worm_speed_rad_s = 1800.0 * 2.0 * 3.14159265358979323846 / 60.0;
    p.duration_s = duration;
    gb_sweep *s = gb_sweep_create(&p);
    if (s == NULL || gb_sweep_add_axis(s, "friction.mu=0,0.02,0.05,0.07,0.1") != GB_OK) {
        fprintf(stderr, "bench_sweep: %s\n", gb_error_message());
        return 70;
    }
    size_t n = gb_sweep_point_count(s);
    printf("bench_sweep: paper Table 9 friction sweep, %zu points at 1800 rpm, 8 N m, "
           "%g s recorded + %g s settling, %s, params %s\n", n, duration, p.settle_s,
           gb_integrator_name(p.integrator), path);
    char *text[3] = {NULL, NULL, NULL};
    double best[3] = {0, 0, 0};
    for (int jobs = 1; jobs <= 2; jobs++) {
        gb_sweep_options o;
        gb_sweep_options_init(&o);
        o.jobs = jobs;
        best[jobs] = 1e300;
        for (int r = 0; r < repeats; r++) {
            gb_sweep_result *res = NULL;
            double t0 = now();
            int rc = gb_sweep_run(s, &o, &res, NULL, NULL);
            double dt = now() - t0;
            if (rc != GB_OK || gb_sweep_result_status(res) != GB_OK) {
                fprintf(stderr, "bench_sweep: %s\n", gb_error_message());
                return 70;
            }
            if (dt < best[jobs])
                best[jobs] = dt;
            if (text[jobs] == NULL) {
                json_t *doc = gb_sweep_result_json(res);
                text[jobs] = json_dumps(doc, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
                json_decref(doc);
            }
            if (jobs == 1 && r == 0) {
                printf("  mu      friction x mean  mesh x mean  friction x harm  mesh y harm  "
                       "Index_TSA worm x/y/z (N)              efficiency\n");
                for (size_t i = 0; i < gb_sweep_result_count(res); i++) {
                    const gb_sweep_point *pt = gb_sweep_result_point(res, i);
                    const gb_contributions *c = &pt->result;
                    printf("  %-6s  %15.5g  %11.5g  %15.4g  %11.4g  %10.4g %10.4g %10.4g  %10.5f\n",
                           gb_sweep_axis_value(s, 0, i), c->value[0][0][2].mean,
                           c->value[0][0][0].mean, c->value[0][0][2].harmonics,
                           c->value[0][1][0].harmonics, c->bearing_index[0][0],
                           c->bearing_index[0][1], c->bearing_index[0][2], c->efficiency);
                }
            }
            gb_sweep_result_destroy(res);
        }
        printf("  %d thread%s: %.3f s for %zu points = %.2f points/s (best of %d)\n", jobs,
               jobs == 1 ? " " : "s", best[jobs], n, (double)n / best[jobs], repeats);
    }
    int same = text[1] != NULL && text[2] != NULL && strcmp(text[1], text[2]) == 0;
    printf("  speed-up 2 threads / 1: %.2f; results identical bit for bit: %s\n",
           best[1] / best[2], same ? "yes" : "NO");
    free(text[1]);
    free(text[2]);
    gb_sweep_destroy(s);
    return same ? 0 : 1;
}
