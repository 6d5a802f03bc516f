/* outside.c: a program that knows gearbench only as an installed library (built by
 * tests/install/test_install.sh through pkg-config and through find_package). It checks
 * against known answers that
 * - the library linked is the version of the headers (gb_version, GB_VERSION_STRING);
 * - the shipped default parameters are found through the installed data folder
 *   (PREFIX/share/gearbench/worm-gear.ini, PREFIX = argv[1]) and load, with the mesh
 *   stiffness surface they name beside them;
 * - the modes of that gearbox come out as docs/model.md lists them (8, ascending, the
 *   first and last to the table's 0.1 Hz) with the Rayleigh damping ratio
 *   alpha / (2 omega) + beta omega / 2 of the loaded alpha and beta;
 * - the measurement chain on a recording made in memory (an exact shaft angle at
 *   1200 rpm, and an accelerometer of known orders: 0.5 at order 3, 0.2 at order 7)
 *   gives 1200 rpm and those amplitudes.
 * Prints the figures; exits 0 when all hold, 1 naming the first that does not. */
#define _DEFAULT_SOURCE   /* realpath, M_PI under -std=c17 */
#include <gearbench/gearbench.h>

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures;

static void check(int ok, const char *what)
{
    printf("%s: %s\n", ok ? "ok" : "FAILED", what);
    if (!ok)
        failures++;
}

static int fail_call(const char *call)
{
    fprintf(stderr, "outside: %s: %s (%s)\n", call, gb_error_message(), gb_strerror(gb_error_code()));
    return 1;
}

static int modes_of_the_shipped_gearbox(const char *prefix)
{
    char path[GB_PATH_MAX], expect[PATH_MAX + 64], real[PATH_MAX];
    if (gb_params_default_path(path, sizeof path) != GB_OK)
        return fail_call("gb_params_default_path");
    printf("default parameters: %s\n", path);
    if (realpath(prefix, real) == NULL) {
        perror(prefix);
        return 1;
    }
    snprintf(expect, sizeof expect, "%s/share/gearbench/worm-gear.ini", real);
    check(strcmp(path, expect) == 0, "the default parameter file is the installed one");
    gb_params p;
    gb_params_init(&p);
    if (gb_params_load(&p, path) != GB_OK || gb_params_validate(&p) != GB_OK)
        return fail_call("gb_params_load");
    snprintf(expect, sizeof expect, "%s/share/gearbench/mesh-stiffness.csv", real);
    check(strcmp(p.mesh_surface, expect) == 0, "its mesh surface is the installed one");
    gb_mode m[GB_NDOF];
    size_t n = 0;
    if (gb_modes(&p, m, &n) != GB_OK)
        return fail_call("gb_modes");
    for (size_t i = 0; i < n; i++)
        printf("  mode %zu  %9.1f Hz  damping %6.3f  %s\n", i + 1, m[i].frequency_hz,
               m[i].damping_ratio, m[i].dof);
    check(n == GB_NDOF, "8 modes");
    int ascending = 1, rayleigh = 1;
    for (size_t i = 0; i < n; i++) {
        if (i > 0 && !(m[i].frequency_hz >= m[i - 1].frequency_hz))
            ascending = 0;
        double w = 2.0 * M_PI * m[i].frequency_hz;
        double zeta = p.alpha_per_s / (2.0 * w) + p.beta_s * w / 2.0;
        if (fabs(m[i].damping_ratio - zeta) > 1e-12 * zeta)
            rayleigh = 0;
    }
    check(ascending, "frequencies ascending");
    check(rayleigh, "damping ratio = alpha / (2 omega) + beta omega / 2 for every mode");
    /* docs/model.md's table, printed to 0.1 Hz */
    check(fabs(m[0].frequency_hz - 1149.0) <= 0.05 && strcmp(m[0].dof, "theta_g") == 0,
          "mode 1: 1149.0 Hz, theta_g (docs/model.md)");
    check(fabs(m[7].frequency_hz - 15254.6) <= 0.05 && strcmp(m[7].dof, "theta_w") == 0,
          "mode 8: 15254.6 Hz, theta_w (docs/model.md)");
    return 0;
}

static int chain_on_a_recording_in_memory(void)
{
    const double fs = 25600.0, rpm = 1200.0, seconds = 2.0;
    const double a3 = 0.5, a7 = 0.2, phase7 = 0.3;
    size_t n = (size_t)(fs * seconds);
    double *angle = malloc(n * sizeof *angle), *acc = malloc(n * sizeof *acc);
    if (angle == NULL || acc == NULL)
        return 1;
    for (size_t i = 0; i < n; i++) {
        double theta = 2.0 * M_PI * rpm / 60.0 * ((double)i / fs);
        angle[i] = theta;
        acc[i] = a3 * sin(3.0 * theta) + a7 * cos(7.0 * theta + phase7);
    }
    gb_recording *rec = gb_recording_create();
    if (rec == NULL || gb_recording_add_owned(rec, "angle_worm", "rad", fs, angle, n) != GB_OK ||
        gb_recording_add_owned(rec, "acc", "m/s^2", fs, acc, n) != GB_OK)
        return fail_call("gb_recording_add_owned");
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "angle_worm";
    opt.tach_source = GB_TACH_ANGLE;
    opt.samples_per_rev = 256;
    opt.mesh_order = 3;
    const char *channels[] = { "acc" };
    opt.channels = channels;
    opt.n_channels = 1;
    gb_chain_result *res = gb_chain_run(rec, &opt);
    if (res == NULL)
        return fail_call("gb_chain_run");
    const gb_chain_channel *c = &res->channels[0];
    printf("chain: %zu revolutions, %.6f rpm; acc: order 3 %.7f, order 7 %.7f, order 5 %.2e\n",
           res->revolutions, res->mean_rpm, c->index, c->orders[7], c->orders[5]);
    /* the angle is exact and the speed constant: the tolerances are the resampler's
     * band-limited interpolation (a few 1e-6 of full scale, docs/angle.md), with margin */
    check(fabs(res->mean_rpm - rpm) <= 1e-6 * rpm, "mean speed 1200 rpm");
    check(fabs(c->index - a3) <= 1e-5 * a3, "order 3 amplitude 0.5 (the index)");
    check(fabs(c->orders[7] - a7) <= 1e-5 * a7, "order 7 amplitude 0.2");
    check(c->orders[5] <= 1e-5, "no order 5");
    gb_chain_result_destroy(res);
    gb_recording_destroy(rec);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: outside PREFIX (where gearbench is installed)\n");
        return 2;
    }
    printf("gearbench %s (headers %s, %d.%d.%d)\n", gb_version(), GB_VERSION_STRING,
           GB_VERSION_MAJOR, GB_VERSION_MINOR, GB_VERSION_PATCH);
    check(strcmp(gb_version(), GB_VERSION_STRING) == 0, "library version = header version");
    if (modes_of_the_shipped_gearbox(argv[1]) != 0 || chain_on_a_recording_in_memory() != 0)
        return 1;
    if (failures) {
        printf("%d check(s) failed\n", failures);
        return 1;
    }
    printf("all checks passed\n");
    return 0;
}
