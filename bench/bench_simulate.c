/* bench_simulate: the numerical bench's speed against its targets (one core).
 * 1. one simulated second (+ 0.1 s settling) of the paper's gearbox with the shipped
 *    mesh stiffness surface and beta = 5e-4 s on CVODE: the integration alone (observer,
 *    no recording) and the whole gb_simulate (channels + tach synthesis), target a few
 *    tens of milliseconds;
 * 2. the same with RK4 where it is stable (beta = 1e-5 s, h = 1e-5 s -> 9.77e-6 s), and
 *    the step RK4 would need at beta = 5e-4 s;
 * 3. the same model in numpy + scipy solve_ivp(Radau) (bench/simulate_scipy.py, with a
 *    cosine stiffness ripple both sides can evaluate exactly): the speed ratio, target
 *    >= 200x, and the agreement of the two results.
 * usage: bench_simulate [--repeat N] [--no-python] */
#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define TARGET_CVODE_S 0.05
#define TARGET_RATIO 200.0

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct acc {
    double f, torque;
    double complex bgy, te;
    size_t n;
} acc;

static int observer(const gb_model_state *s, void *user)
{
    acc *a = user;
    double complex ph = cexp(-I * 2.0 * M_PI * a->f * s->t);
    a->bgy += s->bearing_gear[1] * ph;
    a->te += s->delta * ph;
    a->torque += s->input_torque;
    a->n++;
    return 0;
}

/* Best of `repeat` wall times of one run; fills *a from the last. */
static double time_observe(const gb_params *p, int repeat, acc *a, int record)
{
    double best = INFINITY;
    for (int r = 0; r < repeat; r++) {
        memset(a, 0, sizeof *a);
        a->f = p->worm_speed_rad_s / (2.0 * M_PI) * p->worm_starts;
        gb_recording *rec = NULL;
        double t0 = now();
        int rc = gb_simulate_observe(p, observer, a, record ? &rec : NULL, NULL, NULL);
        double t1 = now();
        gb_recording_destroy(rec);
        if (rc != GB_OK) {
            fprintf(stderr, "bench_simulate: %s\n", gb_error_message());
            exit(1);
        }
        if (t1 - t0 < best)
            best = t1 - t0;
    }
    return best;
}

static const char *find_params(char *buf, size_t n)
{
    if (gb_params_default_path(buf, n) != GB_OK) {
        fprintf(stderr, "bench_simulate: %s\n", gb_error_message());
        exit(1);
    }
    return buf;
}

int main(int argc, char **argv)
{
    int repeat = 5, python = 1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
            repeat = atoi(argv[++i]) > 0 ? atoi(argv[i]) : 1;
        else if (strcmp(argv[i], "--no-python") == 0)
            python = 0;
        else {
            fprintf(stderr, "usage: bench_simulate [--repeat N] [--no-python]\n");
            return 64;
        }
    }
    char path[GB_PATH_MAX];
    gb_params p;
    gb_params_init(&p);
    if (gb_params_load(&p, find_params(path, sizeof path)) != GB_OK) {
        fprintf(stderr, "bench_simulate: %s\n", gb_error_message());
        return 1;
    }
    printf("bench_simulate: 1 s simulated + %g s settling at %g rpm, %g N m, %g Hz output "
           "(best of %d, one core)\n", p.settle_s, p.worm_speed_rad_s * 30 / M_PI,
           p.gear_torque_Nm, p.sample_rate_Hz, repeat);
    printf("  surface: %s\n", p.mesh_surface);

    acc a;
    long steps = 0;
    double t_int = time_observe(&p, repeat, &a, 0);
    double t_full = time_observe(&p, repeat, &a, 1);
    printf("  cvode, beta %g s, rtol %g, atol %g:\n", p.beta_s, p.rtol, p.atol);
    printf("    integration + per-sample state:  %8.4f s   (target <= %.3f s) %s\n", t_int,
           TARGET_CVODE_S, t_int <= TARGET_CVODE_S ? "ok" : "MISSED");
    printf("    whole gb_simulate (13 channels): %8.4f s\n", t_full);
    printf("    Index_TSA-like amplitude at the mesh order: bearing_gear_y %.4g N, te %.4g m\n",
           2 * cabs(a.bgy) / (double)a.n, 2 * cabs(a.te) / (double)a.n);

    gb_params r = p;
    r.beta_s = 1e-5;
    r.integrator = GB_INTEGRATOR_RK4;
    r.step_s = 1e-5;
    double hmax;
    gb_rk4_check(&p, 1e-5, &hmax, NULL, 0);
    double t_rk4 = time_observe(&r, repeat, &a, 0);
    double amp_rk4 = 2 * cabs(a.bgy) / (double)a.n;
    gb_params rc = r;
    rc.integrator = GB_INTEGRATOR_CVODE;
    double t_cv5 = time_observe(&rc, repeat, &a, 0);
    double amp_cv5 = 2 * cabs(a.bgy) / (double)a.n;
    printf("  beta 1e-5 s (the paper's step is stable): rk4 h = %.4g s %8.4f s, cvode %8.4f s; "
           "bearing_gear_y index rk4 %.5g N, cvode %.5g N\n",
           1.0 / p.sample_rate_Hz / ceil(1.0 / p.sample_rate_Hz / 1e-5), t_rk4, t_cv5, amp_rk4,
           amp_cv5);
    printf("  beta 5e-4 s: rk4 needs h <= %.3g s (%.0f steps per simulated second)\n", hmax,
           ceil(1.0 / hmax));
    (void)steps;

    if (!python)
        return 0;
    if (access("/usr/bin/python3", X_OK) != 0) {
        printf("  scipy comparison skipped: no /usr/bin/python3\n");
        return 0;
    }
    /* The same model on both sides: k(p) = k0 (1 + 0.1 cos 2 pi p), independent of delta. */
    const double k0 = 4.0e8, ripple = 0.1;
    enum { NP = 256 };
    double P[NP], D[2] = {1e-9, 1e-5}, K[NP * 2];
    for (int i = 0; i < NP; i++) {
        P[i] = (double)i / NP;
        K[2 * i] = K[2 * i + 1] = k0 * (1 + ripple * cos(2 * M_PI * P[i]));
    }
    char tmpl[] = "/tmp/bench_simulate_XXXXXX";
    if (mkdtemp(tmpl) == NULL) {
        perror("mkdtemp");
        return 1;
    }
    char csv[GB_PATH_MAX];
    snprintf(csv, sizeof csv, "%s/cosine.csv", tmpl);
    gb_mesh_surface *s = gb_mesh_surface_create(P, NP, D, 2, K);
    if (s == NULL || gb_mesh_surface_write(s, csv) != GB_OK) {
        fprintf(stderr, "bench_simulate: %s\n", gb_error_message());
        return 1;
    }
    gb_mesh_surface_destroy(s);
    gb_params c = p;
    snprintf(c.mesh_surface, sizeof c.mesh_surface, "%s", csv);
    double t_c = time_observe(&c, repeat, &a, 0);
    double c_tq = a.torque / (double)a.n, c_bgy = 2 * cabs(a.bgy) / (double)a.n;
    double c_te = 2 * cabs(a.te) / (double)a.n;
    unlink(csv);
    rmdir(tmpl);

    char dir[GB_PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    /* Only the analytic Jacobian: with a differenced one Radau did not finish in 6 min of
     * CPU on this state (u ~ 1e-12 m, w ~ 1e-8 m/s); simulate_scipy.py --no-jac tries it. */
    for (int nojac = 0; nojac < 1; nojac++) {
        char cmd[2 * GB_PATH_MAX];
        snprintf(cmd, sizeof cmd,
                 "/usr/bin/python3 %s/../bench/simulate_scipy.py --k0 %g --ripple %g --rpm %g "
                 "--torque %g --beta %g --duration %g --settle %g --rtol %g --atol %g --fs %g%s",
                 dir, k0, ripple, p.worm_speed_rad_s * 30 / M_PI, p.gear_torque_Nm, p.beta_s,
                 p.duration_s, p.settle_s, p.rtol, p.atol, p.sample_rate_Hz,
                 nojac ? " --no-jac" : "");
        FILE *f = popen(cmd, "r");
        char line[4096] = "";
        if (f == NULL || fgets(line, sizeof line, f) == NULL) {
            printf("  scipy comparison skipped: '%s' gave no output\n", cmd);
            if (f) pclose(f);
            return 0;
        }
        pclose(f);
        double py_s = NAN, py_tq = NAN, py_bgy = NAN, py_te = NAN;
        char *q;
        if ((q = strstr(line, "\"seconds\": ")) != NULL) py_s = atof(q + 11);
        if ((q = strstr(line, "\"mean_torque\": ")) != NULL) py_tq = atof(q + 15);
        if ((q = strstr(line, "\"bgy_index\": ")) != NULL) py_bgy = atof(q + 13);
        if ((q = strstr(line, "\"te_index\": ")) != NULL) py_te = atof(q + 12);
        if (!isfinite(py_s)) {
            printf("  scipy comparison failed: %s", line);
            return 0;
        }
        printf("  same model, cosine ripple 10 %%: C cvode %.4f s, scipy Radau (%s Jacobian) %.3f s:"
               " ratio %.0fx (target >= %.0fx) %s\n", t_c, nojac ? "differenced" : "analytic",
               py_s, py_s / t_c, TARGET_RATIO, py_s / t_c >= TARGET_RATIO ? "ok" : "MISSED");
        printf("    agreement: mean input torque %.9g vs %.9g N m, bearing_gear_y index %.5g vs "
               "%.5g N, te index %.5g vs %.5g m\n", c_tq, py_tq, c_bgy, py_bgy, c_te, py_te);
    }
    return 0;
}
