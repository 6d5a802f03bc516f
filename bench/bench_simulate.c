/* bench_simulate: the numerical bench's speed against the LP model issue's targets (one
 * core), every figure printed next to its target with a verdict:
 * 1. one simulated second (+ 0.1 s settling) of the paper's gearbox (shipped mesh
 *    stiffness surface, beta = 5e-4 s) on CVODE, three timers: [A] the stepper and its
 *    states at the output times alone, [B] gb_simulate_observe without a recording (+
 *    surface load, statics, per-sample channels and observer: the target, a few tens of
 *    milliseconds, <= 50 ms) and [C] the whole gb_simulate;
 *    The same on radau5 (Radau IIA order 5 with steps ending on the surface's pitch-cell
 *    edges) at the same tolerances, with its accuracy against the same reference;
 * 2. RK4 with a stable step, target comparable with (1): at beta = 1e-5 s (the paper's
 *    step 1e-5 s is stable) and at beta = 5e-4 s (h below the stability limit);
 * 3. the same model (same surface CSV, parameters, statics start, rtol and per-component
 *    atol) in numpy + scipy solve_ivp(Radau) (bench/simulate_scipy.py), target >= 200x:
 *    with the analytic Jacobian on the deviation state (the strict comparison), plain
 *    (the state itself, Radau's own differenced Jacobian) and the deviation state without
 *    a Jacobian, each under a wall-clock cap; the agreement of the four results.
 *    The ratios compare like with like: scipy's timer covers solve_ivp alone (solver
 *    set-up, integration, the state at the t_eval output times), so the C figure they are
 *    taken against covers the stepper's set-up, the integration and the state at the same
 *    output times (time_state), not the surface load, the statics, the output channels
 *    or the observer, which both sides do outside their timers.
 * usage: bench_simulate [--repeat N] [--cap S] [--no-python] */
#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"

#include <complex.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "bench_clock.h"

#define TARGET_CVODE_S 0.05   /* "a few tens of milliseconds" */
#define TARGET_RATIO 200.0
#define RK4_COMPARABLE 2.0    /* "comparable": within 2x of CVODE at beta 5e-4 s */
/* Agreement: the tolerance study in docs/model.md moves the mesh-order indices by
 * <= 1e-4 relative between rtol 1e-6 and 1e-10, so two integrators at rtol 1e-6 may differ
 * by a few 1e-4; the mean torque is a static quantity, fixed to ~1e-9 by the statics. */
#define AGREE_INDEX 1e-3
#define AGREE_TORQUE 1e-6
/* The accuracy reference (cvode far below the default tolerances) and the tighter cvode
 * run whose mesh-order index is at least as accurate as scipy Radau's at rtol 1e-6. */
#define REF_RTOL 1e-10
#define REF_ATOL 1e-18
#define EQ_RTOL 1e-8
#define EQ_ATOL 1e-14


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

/* The results compared across integrators: mean input torque (N m) and the mesh-order
 * amplitudes (Index_TSA-like) of bearing_gear_y (N) and of te (m). */
typedef struct result {
    double torque, bgy, te;
} result;

static result acc_result(const acc *a)
{
    result r = {a->torque / (double)a->n, 2 * cabs(a->bgy) / (double)a->n,
                2 * cabs(a->te) / (double)a->n};
    return r;
}

static void die(void)
{
    fprintf(stderr, "bench_simulate: %s\n", gb_error_message());
    exit(1);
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
        if (rc != GB_OK)
            die();
        if (t1 - t0 < best)
            best = t1 - t0;
    }
    return best;
}

/* Like-for-like with scipy's timer (solve_ivp alone): the stepper's set-up, the
 * integration and the state at every output time into an n x 16 array, as gb_simulate
 * steps it; the model (the surface CSV) and the statics u0 are made before the timer,
 * the output channels after it (gb_model_evaluate into the observer), as the Python
 * side computes its channels from sol.y after its timer. Best of `repeat`; the stats
 * and *a from the last run. */
static double time_state(const gb_model *m, const gb_params *p, const double u0[GB_NDOF],
                         int repeat, acc *a, long *steps, long *nfe)
{
    gb_stepper_options opt;
    gb_stepper_options_from_params(&opt, p);
    double fs = p->sample_rate_Hz, dt = 1.0 / fs;
    size_t n0 = (size_t)llround(p->settle_s * fs), n = (size_t)llround(p->duration_s * fs);
    double best = INFINITY, *Y = NULL;
    for (int r = 0; r < repeat; r++) {
        free(Y);
        double t0 = now();
        Y = malloc(n * GB_NSTATE * sizeof *Y);
        gb_stepper *st = gb_stepper_create(m, &opt);
        double y[GB_NSTATE] = {0};
        memcpy(y, u0, GB_NDOF * sizeof *u0);
        if (Y == NULL || st == NULL || gb_stepper_reset(st, 0.0, y) != GB_OK)
            die();
        if (n0 > 0 && gb_stepper_advance(st, (double)n0 * dt, y) != GB_OK)
            die();
        for (size_t j = 0; j < n; j++)
            if (gb_stepper_advance(st, (double)(n0 + j) * dt, Y + j * GB_NSTATE) != GB_OK)
                die();
        double t1 = now();
        gb_stepper_stats(st, steps, nfe);
        gb_stepper_destroy(st);
        if (t1 - t0 < best)
            best = t1 - t0;
    }
    memset(a, 0, sizeof *a);
    a->f = p->worm_speed_rad_s / (2.0 * M_PI) * p->worm_starts;
    gb_model_state s;
    for (size_t j = 0; j < n; j++) {
        double t = (double)(n0 + j) * dt;
        gb_model_evaluate(m, t, Y + j * GB_NSTATE, &s);
        observer(&s, a);
    }
    free(Y);
    return best;
}

static double rel(double a, double b)
{
    return fabs(a - b) / fmax(fabs(a), fabs(b));
}

/* One scipy variant's report (simulate_scipy.py's JSON line). */
typedef struct pyrun {
    const char *variant, *label;
    int ok, finished, steady;
    double seconds, t_reached, t_end, rates[4];
    long rhs, jac;
    double statics_rel, check[3];
    int have_check;
    char versions[128];
    result r;
} pyrun;

static double jnum(json_t *o, const char *key)
{
    json_t *v = json_object_get(o, key);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

static int run_python(const char *args, pyrun *pr)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/bench/simulate_scipy.py %s --variant %s",
             GB_SOURCE_DIR, args, pr->variant);
    fflush(stdout);
    FILE *f = popen(cmd, "r");
    char line[8192] = "";
    if (f == NULL) {
        printf("    %s: cannot run python: %s\n", pr->label, cmd);
        return -1;
    }
    char *got = fgets(line, sizeof line, f);
    int st = pclose(f);
    json_error_t err;
    json_t *o = got ? json_loads(line, 0, &err) : NULL;
    if (o == NULL || st != 0) {
        printf("    %s: simulate_scipy.py failed (status %d): %s\n", pr->label, st,
               got ? line : "no output");
        json_decref(o);
        return -1;
    }
    pr->ok = 1;
    pr->finished = json_is_true(json_object_get(o, "finished"));
    pr->steady = json_is_true(json_object_get(o, "steady"));
    pr->seconds = jnum(o, "seconds");
    pr->t_reached = jnum(o, "t_reached");
    pr->t_end = jnum(o, "t_end");
    pr->rhs = (long)jnum(o, "rhs_evals");
    pr->jac = (long)jnum(o, "jac_evals");
    pr->statics_rel = jnum(o, "statics_rel");
    json_t *w = json_object_get(o, "rate_windows");
    for (size_t i = 0; i < 4; i++)
        pr->rates[i] = json_is_array(w) && i < json_array_size(w)
                           ? json_number_value(json_array_get(w, i)) : NAN;
    json_t *c = json_object_get(o, "surface_check");
    pr->have_check = json_is_array(c) && json_array_size(c) == 3;
    for (size_t i = 0; i < 3; i++)
        pr->check[i] = pr->have_check ? json_number_value(json_array_get(c, i)) : NAN;
    json_t *ver = json_object_get(o, "versions");
    snprintf(pr->versions, sizeof pr->versions, "%s", json_is_string(ver) ? json_string_value(ver) : "?");
    pr->r.torque = jnum(o, "mean_torque");
    pr->r.bgy = jnum(o, "bgy_index");
    pr->r.te = jnum(o, "te_index");
    json_decref(o);
    return 0;
}

/* Surface points for the Python re-implementation to reproduce: random pitch fractions,
 * compressions over the grid, below it and above it (clamped). */
static int write_surface_check(const char *path, const char *surface)
{
    gb_mesh_surface *s = gb_mesh_surface_load(surface);
    if (s == NULL)
        return -1;
    size_t nd;
    const double *D;
    gb_mesh_surface_grid(s, NULL, &nd, NULL, &D, NULL);
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        gb_mesh_surface_destroy(s);
        return -1;
    }
    unsigned long long x = 88172645463325252ULL;
    for (int i = 0; i < 400; i++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        double p = (double)(x >> 11) / 9007199254740992.0;
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        double r = (double)(x >> 11) / 9007199254740992.0;
        double d = D[0] * pow(D[nd - 1] / D[0] * 1.4, r) / 1.2;   /* 0.83 D0 .. 1.17 Dmax */
        double kp, kd, k = gb_mesh_surface_eval(s, p, d, &kp, &kd);
        fprintf(f, "%.17g %.17g %.17g %.17g %.17g\n", p, d, k, kp, kd);
    }
    gb_mesh_surface_destroy(s);
    return fclose(f) == 0 ? 0 : -1;
}

static const char *verdict(int met)
{
    return met ? "MET" : "MISSED";
}

int main(int argc, char **argv)
{
    int repeat = 5, python = 1;
    double cap = 50.0;   /* three capped runs stay within the bench's ~3 minutes */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
            repeat = atoi(argv[++i]) > 0 ? atoi(argv[i]) : 1;
        else if (strcmp(argv[i], "--cap") == 0 && i + 1 < argc)
            cap = atof(argv[++i]) > 0 ? atof(argv[i]) : 50.0;
        else if (strcmp(argv[i], "--no-python") == 0)
            python = 0;
        else {
            fprintf(stderr, "usage: bench_simulate [--repeat N] [--cap S] [--no-python]\n");
            return 64;
        }
    }
    char path[GB_PATH_MAX];
    if (gb_params_default_path(path, sizeof path) != GB_OK)
        die();
    gb_params p;
    gb_params_init(&p);
    if (gb_params_load(&p, path) != GB_OK)
        die();
    /* part 1 is CVODE's (the shipped file's integrator is radau5, the default) */
    p.integrator = GB_INTEGRATOR_CVODE;
    double span = p.settle_s + p.duration_s;
    printf("bench_simulate: %g s simulated (%g s settling + %g s recorded) at %g rpm, %g N m, "
           "%g Hz output (best of %d, one core)\n", span, p.settle_s, p.duration_s,
           p.worm_speed_rad_s * 30 / M_PI, p.gear_torque_Nm, p.sample_rate_Hz, repeat);
    printf("  parameters: %s\n  surface: %s\n", path, p.mesh_surface);

    gb_model *m = gb_model_create(&p);
    double u0[GB_NDOF];
    if (m == NULL || gb_model_statics(m, u0, NULL, NULL) != GB_OK)
        die();
    size_t n_out = (size_t)llround(p.duration_s * p.sample_rate_Hz);

    /* 1. CVODE. Three timers: [A] what scipy's covers, [B] what a user of
     * gb_simulate_observe waits for, [C] the whole gb_simulate. */
    acc a;
    long cv_steps = 0, cv_nfe = 0;
    double t_ll = time_state(m, &p, u0, repeat, &a, &cv_steps, &cv_nfe);
    result rc_ll = acc_result(&a);
    double t_int = time_observe(&p, repeat, &a, 0);
    result rc_c = acc_result(&a);
    double t_full = time_observe(&p, repeat, &a, 1);
    gb_params pref = p;
    pref.rtol = REF_RTOL;
    pref.atol = REF_ATOL;
    double t_ref = time_observe(&pref, 1, &a, 0);
    result res_ref = acc_result(&a);
    printf("\n   timers: [A] integration + the state at the %zu output times: stepper set-up, "
           "steps, gb_stepper_advance per sample into an array (what scipy's timer covers: "
           "solve_ivp with t_eval); no surface load, statics or output channels\n"
           "           [B] gb_simulate_observe without a recording: [A] + loading the surface "
           "CSV, the statics, gb_model_evaluate (13 channels) and the bench observer's cexp per "
           "sample\n"
           "           [C] the whole gb_simulate: [B] + the recording with band-limited tach "
           "synthesis\n", n_out);
    printf("\n1. cvode, beta %g s, rtol %g, atol %g on u and %g on w (%ld steps, %ld rhs "
           "evaluations):\n", p.beta_s, p.rtol, p.atol, p.atol * p.sample_rate_Hz, cv_steps,
           cv_nfe);
    printf("   [A] integration + output-time states: %8.4f s   (the figure the scipy ratios "
           "use)\n", t_ll);
    printf("   [B] gb_simulate_observe:              %8.4f s   target <= %.3f s (a few tens "
           "of ms): %s\n", t_int, TARGET_CVODE_S, verdict(t_int <= TARGET_CVODE_S));
    printf("   [C] whole gb_simulate (13 channels):  %8.4f s   (no target)\n", t_full);
    printf("   mesh-order amplitude: bearing_gear_y %.7g N, te %.7g m; mean input torque "
           "%.10g N m ([A]'s states give %.1e / %.1e / %.1e relative)\n", rc_c.bgy, rc_c.te,
           rc_c.torque, rel(rc_ll.bgy, rc_c.bgy), rel(rc_ll.te, rc_c.te),
           rel(rc_ll.torque, rc_c.torque));
    printf("   accuracy reference, cvode at rtol %g, atol %g (%.3f s): bearing_gear_y %.7g N; "
           "the default run's error %.1e\n", REF_RTOL, REF_ATOL, t_ref, res_ref.bgy,
           rel(rc_c.bgy, res_ref.bgy));

    /* 1b. radau5 at the same tolerances */
    gb_params prad = p;
    prad.integrator = GB_INTEGRATOR_RADAU5;
    long rd_steps = 0, rd_nfe = 0;
    double t_rad_ll = time_state(m, &prad, u0, repeat, &a, &rd_steps, &rd_nfe);
    result rc_rll = acc_result(&a);
    double t_rad = time_observe(&prad, repeat, &a, 0);
    result rc_r = acc_result(&a);
    double err_c = rel(rc_c.bgy, res_ref.bgy), err_r = rel(rc_r.bgy, res_ref.bgy);
    printf("   radau5 (Radau IIA order 5, steps end on the surface's pitch-cell edges), the same "
           "rtol and atol (%ld steps, %ld rhs evaluations):\n", rd_steps, rd_nfe);
    printf("   [A] integration + output-time states: %8.4f s   (%.1fx cvode's [A])\n", t_rad_ll,
           t_ll / t_rad_ll);
    printf("   [B] gb_simulate_observe:              %8.4f s   target <= %.3f s: %s (%.1fx "
           "cvode's [B]); bearing_gear_y %.7g N, error %.1e (cvode's %.1e; [A]'s states %.1e)\n",
           t_rad, TARGET_CVODE_S, verdict(t_rad <= TARGET_CVODE_S), t_int / t_rad, rc_r.bgy,
           err_r, err_c, rel(rc_rll.bgy, res_ref.bgy));

    /* 2. RK4 with a stable step */
    double hmax;
    gb_rk4_check(&p, 1e-5, &hmax, NULL, 0);   /* unstable at 1e-5 s: only the limit */
    if (!(hmax > 0.0 && isfinite(hmax)))
        die();
    gb_params r = p;
    r.beta_s = 1e-5;
    r.integrator = GB_INTEGRATOR_RK4;
    r.step_s = 1e-5;
    double dt = 1.0 / p.sample_rate_Hz;
    double t_rk4 = time_observe(&r, repeat, &a, 0);
    double amp_rk4 = acc_result(&a).bgy;
    gb_params rc = r;
    rc.integrator = GB_INTEGRATOR_CVODE;
    double t_cv5 = time_observe(&rc, repeat, &a, 0);
    double amp_cv5 = acc_result(&a).bgy;
    gb_params r2 = p;
    r2.integrator = GB_INTEGRATOR_RK4;
    r2.step_s = hmax;   /* the stepper rounds down to a divisor of the output interval */
    double h2 = dt / ceil(dt / hmax * (1.0 - 1e-12));
    double t_rk4b = time_observe(&r2, repeat < 2 ? repeat : 2, &a, 0);
    result rr = acc_result(&a);
    printf("\n2. rk4 with a stable step, target comparable with cvode at beta 5e-4 s "
           "(within %.0fx of %.4f s):\n", RK4_COMPARABLE, t_int);
    printf("   beta 1e-5 s, h = %.4g s (the paper's step, stable): %8.4f s = %.1fx: %s "
           "(cvode at beta 1e-5 s: %.4f s; bearing_gear_y index rk4 %.5g N, cvode %.5g N)\n",
           dt / ceil(dt / 1e-5 * (1.0 - 1e-12)), t_rk4, t_rk4 / t_int,
           verdict(t_rk4 <= RK4_COMPARABLE * t_int), t_cv5, amp_rk4, amp_cv5);
    printf("   beta 5e-4 s, h = %.4g s (stable limit %.4g s, %.0f steps per simulated second): "
           "%8.4f s = %.0fx: %s (bearing_gear_y index %.7g N, error %.1e)\n",
           h2, hmax, 1.0 / h2, t_rk4b, t_rk4b / t_int,
           verdict(t_rk4b <= RK4_COMPARABLE * t_int), rr.bgy, rel(rr.bgy, res_ref.bgy));

    if (!python) {
        gb_model_destroy(m);
        return 0;
    }
    printf("\n3. the same model in numpy + scipy solve_ivp(method=\"Radau\"), the same %g s, "
           "target >= %.0fx; ratio = scipy's solve_ivp time / C's [A] (like for like: both "
           "timers cover the solver's set-up, the integration and the state at the %zu output "
           "times, neither the surface set-up, the statics nor the output channels); cvode's "
           "[A] %.4f s ([B] %.4f s); wall-clock cap %g s per run\n", span, TARGET_RATIO, n_out,
           t_ll, t_int, cap);
    if (access("/usr/bin/python3", X_OK) != 0) {
        printf("   skipped: no /usr/bin/python3\n");
        gb_model_destroy(m);
        return 0;
    }
    if (p.speed_ripple_fraction > 0.0 || strchr(p.mesh_surface, '\'') != NULL) {
        printf("   skipped: simulate_scipy.py has no motor speed ripple / cannot quote the "
               "surface path\n");
        gb_model_destroy(m);
        return 0;
    }

    char tmpl[] = "/tmp/bench_simulate_XXXXXX", check[GB_PATH_MAX] = "";
    if (mkdtemp(tmpl) == NULL) {
        perror("bench_simulate: mkdtemp");
        return 1;
    }
    char args[6144];
    int len;
    if (p.mesh_constant_N_per_m > 0.0) {
        len = snprintf(args, sizeof args, "--mesh-constant %.17g", p.mesh_constant_N_per_m);
    } else {
        snprintf(check, sizeof check, "%s/surface-check.txt", tmpl);
        if (write_surface_check(check, p.mesh_surface) != 0)
            die();
        len = snprintf(args, sizeof args, "--surface '%s' --check-surface %s", p.mesh_surface,
                       check);
    }
    double kb[6];
    for (int i = 0; i < 3; i++) {
        kb[i] = isnan(p.bearing_worm_N_per_m[i]) ? p.bearing_N_per_m : p.bearing_worm_N_per_m[i];
        kb[3 + i] = isnan(p.bearing_gear_N_per_m[i]) ? p.bearing_N_per_m : p.bearing_gear_N_per_m[i];
    }
    len += snprintf(args + len, sizeof args - (size_t)len,
                    " --hand %d --rotation %d --zw %d --zg %d --phi-deg %.17g --rw %.17g --rg %.17g"
                    " --mw %.17g --jw %.17g --mg %.17g --jg %.17g"
                    " --kb %.17g,%.17g,%.17g,%.17g,%.17g,%.17g --kt %.17g"
                    " --alpha %.17g --beta %.17g --mu %.17g --normal %s --rpm %.17g --torque %.17g"
                    " --duration %.17g --settle %.17g --rtol %.17g --atol %.17g --fs %.17g"
                    " --repeat %d --cap %g --u0=",
                    p.hand, p.rotation, p.worm_starts, p.gear_teeth, p.pressure_angle_rad * 180 / M_PI,
                    p.worm_radius_m, p.gear_radius_m, p.worm_mass_kg, p.worm_inertia_kgm2,
                    p.gear_mass_kg, p.gear_inertia_kgm2, kb[0], kb[1], kb[2], kb[3], kb[4], kb[5],
                    p.shaft_torsional_Nm_per_rad, p.alpha_per_s, p.beta_s, p.mu,
                    p.normal_force == GB_NORMAL_ELASTIC ? "elastic" : "total",
                    p.worm_speed_rad_s * 30 / M_PI, p.gear_torque_Nm, p.duration_s, p.settle_s,
                    p.rtol, p.atol, p.sample_rate_Hz, repeat < 3 ? repeat : 3, cap);
    for (int i = 0; i < GB_NDOF; i++)
        len += snprintf(args + len, sizeof args - (size_t)len, "%s%.17g", i ? "," : "", u0[i]);
    if (len >= (int)sizeof args) {
        fprintf(stderr, "bench_simulate: python command line too long\n");
        return 1;
    }

    pyrun runs[3] = {
        {.variant = "analytic", .label = "analytic Jacobian, deviation state (strict)"},
        {.variant = "plain", .label = "plain: no jac, the state y itself"},
        {.variant = "deviation-fd", .label = "no jac, deviation state"},
    };
    printf("   (rhs: every call of the model function, a differenced Jacobian's included; jac: "
           "Jacobian evaluations)\n");
    printf("   %-45s %8s %7s %5s %7s  %-8s %-7s %s\n", "variant", "wall s", "rhs", "jac",
           "/cvode", "target", "verdict", "bgy index error");
    int nmet = 0, nok = 0;
    double worst_err = 0.0;
    for (int i = 0; i < 3; i++) {
        pyrun *pr = &runs[i];
        if (run_python(args, pr) != 0)
            continue;
        nok++;
        if (pr->finished) {
            double ratio = pr->seconds / t_ll, err = rel(pr->r.bgy, res_ref.bgy);
            worst_err = fmax(worst_err, err);
            nmet += ratio >= TARGET_RATIO;
            printf("   %-45s %8.3f %7ld %5ld %6.0fx  >= %.0fx  %-7s %.1e  (measured over the "
                   "whole %.4g s, not extrapolated; %.0fx cvode's [B])\n", pr->label,
                   pr->seconds, pr->rhs, pr->jac, ratio, TARGET_RATIO,
                   verdict(ratio >= TARGET_RATIO), err, pr->t_end, pr->seconds / t_int);
            continue;
        }
        /* Capped: extrapolate only from a steady step rate (the last three quarters of the
         * run within 25 %), else the cap gives a lower bound only. */
        double rate = pr->rates[3];
        printf("   %-45s %8s %7ld %5s", pr->label, "capped", pr->rhs, "-");
        if (pr->steady && rate > 0) {
            double est = pr->seconds + (pr->t_end - pr->t_reached) / rate;
            nmet += est / t_ll >= TARGET_RATIO;
            printf(" ~%5.0fx  >= %.0fx  %-7s %-7s  (EXTRAPOLATED: stopped at t = %.4g s after "
                   "%.3g s, steady %.3g simulated s per s -> ~%.0f s for %.4g s)\n",
                   est / t_ll, TARGET_RATIO, verdict(est / t_ll >= TARGET_RATIO), "-",
                   pr->t_reached, pr->seconds, rate, est, pr->t_end);
        } else {
            nmet += pr->seconds / t_ll >= TARGET_RATIO;
            printf(" >%5.0fx  >= %.0fx  %-7s %-7s  (stopped at t = %.4g s of %.4g s after "
                   "%.3g s; step rate not steady, %.2g/%.2g/%.2g/%.2g simulated s per s: not "
                   "extrapolated, the ratio is a lower bound)\n", pr->seconds / t_ll,
                   TARGET_RATIO, verdict(pr->seconds / t_ll >= TARGET_RATIO), "-",
                   pr->t_reached, pr->t_end, pr->seconds, pr->rates[0], pr->rates[1],
                   pr->rates[2], pr->rates[3]);
        }
    }
    if (check[0])
        unlink(check);
    rmdir(tmpl);
    if (nok == 0) {
        gb_model_destroy(m);
        return 0;
    }

    printf("   %-45s %8.4f %7s %5s %7s  %-8s %-7s %.1e  (rtol 1e-6 as in 1.)\n", "C cvode [A]",
           t_ll, "", "", "", "", "", rel(rc_c.bgy, res_ref.bgy));
    /* Equal accuracy instead of equal tolerances: scipy's Radau (order 5) lands closer to
     * the reference at rtol 1e-6 than CVODE's BDF does, so also time cvode tightened until
     * its index error is no larger than the worst scipy run's. */
    int nfin = 0;
    for (int i = 0; i < 3; i++)
        nfin += runs[i].ok && runs[i].finished;
    if (nfin > 0) {
        gb_params peq = p;
        peq.rtol = EQ_RTOL;
        peq.atol = EQ_ATOL;
        long eq_steps, eq_nfe;
        double t_eq = time_state(m, &peq, u0, repeat, &a, &eq_steps, &eq_nfe);
        double err_eq = rel(acc_result(&a).bgy, res_ref.bgy);
        printf("   equal accuracy: cvode at rtol %g, atol %g takes %.4f s ([A]), bgy index error "
               "%.1e (%s the worst scipy run's %.1e); ratios", EQ_RTOL, EQ_ATOL, t_eq, err_eq,
               err_eq <= worst_err ? "no larger than" : "LARGER than", worst_err);
        for (int i = 0; i < 3; i++)
            if (runs[i].ok && runs[i].finished)
                printf(" %.0fx", runs[i].seconds / t_eq);
        printf(" (target >= %.0fx: context only, the target is stated at equal settings)\n",
               TARGET_RATIO);
    }

    /* radau5 against the same scipy runs: at the same tolerances, and only counted when
     * its error is no larger than that scipy run's (equal or better accuracy) */
    int rmet = 0, rcount = 0;
    double err_rll = rel(rc_rll.bgy, res_ref.bgy);
    printf("   C radau5 (rtol %g as in 1.): [A] %.4f s, bgy index error %.1e; ratios scipy / "
           "radau5 [A]:", p.rtol, t_rad_ll, err_rll);
    for (int i = 0; i < 3; i++) {
        const pyrun *pr = &runs[i];
        if (!pr->ok || !pr->finished)
            continue;
        double ratio = pr->seconds / t_rad_ll, err = rel(pr->r.bgy, res_ref.bgy);
        int met = ratio >= TARGET_RATIO && err_rll <= err;
        rcount++;
        rmet += met;
        printf(" %s %.0fx (error %.1e vs %.1e: %s) %s;", runs[i].variant, ratio, err_rll, err,
               err_rll <= err ? "as accurate or better" : "LESS ACCURATE", verdict(met));
    }
    printf(" target >= %.0fx\n", TARGET_RATIO);
    printf("   (against radau5's [B] %.4f s, which adds the surface load, statics and per-sample "
           "channels that the scipy timer leaves out:", t_rad);
    for (int i = 0; i < 3; i++)
        if (runs[i].ok && runs[i].finished)
            printf(" %s %.0fx", runs[i].variant, runs[i].seconds / t_rad);
    printf(")\n");

    /* The same model: surface, statics and results */
    const pyrun *p0 = NULL;
    for (int i = 0; i < 3; i++)
        if (runs[i].ok) {
            p0 = &runs[i];
            break;
        }
    printf("   %s; the scipy time is solve_ivp alone (after the imports, the surface set-up "
           "and the statics; its channels from sol.y after the timer; it does include "
           "simulate_scipy.py's per-call wall-clock log for the cap), the C [A] time likewise "
           "the stepper and its output-time states alone\n", p0->versions);
    if (p0->have_check)
        printf("   same surface: the Python re-implementation reproduces gb_mesh_surface_eval at "
               "400 points to %.1e (k), %.1e (dk/dp), %.1e (dk/ddelta) of the largest value\n",
               p0->check[0], p0->check[1], p0->check[2]);
    printf("   same start: the Python statics differ from gb_model_statics by %.1e relative "
           "(both sides start from the C statics)\n", p0->statics_rel);
    printf("   agreement with C cvode (bounds: %.0e mean torque, %.0e indices):\n", AGREE_TORQUE,
           AGREE_INDEX);
    printf("     %-45s %15s %13s %13s\n", "", "torque N m", "bgy_index N", "te_index m");
    printf("     %-45s %15.10g %13.7g %13.7g\n", "C cvode", rc_c.torque, rc_c.bgy, rc_c.te);
    int agree_all = 1;
    for (int i = 0; i < 3; i++) {
        const pyrun *pr = &runs[i];
        if (!pr->ok || !pr->finished)
            continue;
        double et = rel(pr->r.torque, rc_c.torque), eb = rel(pr->r.bgy, rc_c.bgy),
               ee = rel(pr->r.te, rc_c.te);
        int ok = et <= AGREE_TORQUE && eb <= AGREE_INDEX && ee <= AGREE_INDEX;
        agree_all &= ok;
        printf("     %-45s %15.10g %13.7g %13.7g  rel. %.1e / %.1e / %.1e %s\n", pr->label,
               pr->r.torque, pr->r.bgy, pr->r.te, et, eb, ee, ok ? "agree" : "DISAGREE");
    }
    int rk4a = t_rk4 <= RK4_COMPARABLE * t_int, rk4b = t_rk4b <= RK4_COMPARABLE * t_int;
    printf("\nverdict (radau5): [A] %.2f ms ([B] %.2f ms) for the same run at %.1e error (cvode "
           "[A] %.1f ms at %.1e); >= %.0fx over scipy solve_ivp(Radau) at equal or better "
           "accuracy, like for like ([A]): %s\n", t_rad_ll * 1e3, t_rad * 1e3, err_rll,
           t_ll * 1e3, err_c, TARGET_RATIO,
           rcount == 0        ? "no finished scipy run to compare"
           : rmet == rcount ? "MET by every finished comparison"
           : rmet == 0      ? "MISSED by every comparison (ratios above)"
                            : "met by some comparisons only (ratios above)");
    printf("verdict (cvode): 1 s of the paper's gearbox on cvode %s the %.0f ms target (%.1f ms); rk4 "
           "with a stable step is %scomparable at beta 1e-5 s (%.1f ms) and %scomparable at the "
           "paper's beta 5e-4 s (%.0f ms); >= %.0fx over scipy solve_ivp(Radau), like for "
           "like ([A]): %s\n",
           t_int <= TARGET_CVODE_S ? "meets" : "misses", TARGET_CVODE_S * 1e3, t_int * 1e3,
           rk4a ? "" : "NOT ", t_rk4 * 1e3, rk4b ? "" : "NOT ", t_rk4b * 1e3, TARGET_RATIO,
           nmet == nok  ? "MET by every comparison"
           : nmet == 0 ? "MISSED by every comparison (ratios above)"
                       : "met by some comparisons only (verdicts above)");
    if (!agree_all)
        printf("WARNING: the runs do not agree within the bounds: the ratios compare different "
               "answers\n");
    gb_model_destroy(m);
    return 0;
}
