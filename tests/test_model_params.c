/* The model's parameter file (docs/model.md): the paper's defaults, the shipped
 * datasets/worm-gear.ini, unit conversion, mesh_surface relative to the file, every key
 * through --set and back through gb_params_format, and each way a file or assignment
 * can be wrong, with the exact error code and a message that names the place. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *tmp;

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    return tmp == NULL;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static const char *write_file(const char *name, const char *text)
{
    const char *path = gb_test_path(tmp, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

static void defaults_are_the_papers_gearbox(void **state)
{
    (void)state;
    gb_params p;
    assert_int_equal(gb_params_init(&p), GB_OK);
    assert_int_equal(p.hand, 1);
    assert_int_equal(p.rotation, 1);
    assert_int_equal(p.worm_starts, 1);
    assert_int_equal(p.gear_teeth, 30);
    assert_close(p.pressure_angle_rad, 20.0 * M_PI / 180.0, 0, 1e-15);
    assert_close(p.worm_radius_m, 0.016, 0, 1e-15);
    assert_close(p.gear_radius_m, 0.0452, 0, 1e-15);
    assert_true(isnan(p.lead_angle_rad));
    assert_close(p.mu, 0.05, 0, 0);
    assert_close(p.alpha_per_s, 1.0, 0, 0);
    assert_close(p.beta_s, 5e-4, 0, 0);
    assert_close(p.bearing_N_per_m, 1e8, 0, 0);
    assert_close(p.shaft_torsional_Nm_per_rad, 5.5e5, 0, 0);
    assert_close(p.worm_mass_kg, 0.8, 0, 0);
    assert_close(p.gear_inertia_kgm2, 9e-4, 0, 0);
    assert_close(p.sample_rate_Hz, 25600, 0, 0);
    assert_int_equal(p.worm_ppr, 25);
    assert_int_equal(p.gear_ppr, 215);
    assert_int_equal(p.integrator, GB_INTEGRATOR_RADAU5); /* the default (README "The default integrator") */
    /* no stiffness source yet: validation says so */
    assert_int_equal(gb_params_validate(&p), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "mesh"));
    p.mesh_constant_N_per_m = 2e8;
    assert_int_equal(gb_params_validate(&p), GB_OK);
}

static void shipped_file_loads_and_validates(void **state)
{
    (void)state;
    char path[GB_PATH_MAX];
    assert_int_equal(gb_params_default_path(path, sizeof path), GB_OK);
    assert_non_null(strstr(path, "worm-gear.ini"));
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, path), GB_OK);
    assert_int_equal(gb_params_validate(&p), GB_OK);
    assert_close(p.lead_angle_rad, 5.38 * M_PI / 180.0, 0, 1e-15);
    char warn[256];
    assert_int_equal(gb_params_warnings(&p, warn, sizeof warn), 0);
    /* mesh_surface resolved against the file's folder */
    char expect[GB_PATH_MAX];
    snprintf(expect, sizeof expect, "%s/datasets/mesh-stiffness.csv", gb_test_source_dir());
    assert_string_equal(p.mesh_surface, expect);
    assert_close(p.worm_speed_rad_s, 1200.0 * 2 * M_PI / 60.0, 0, 1e-15);
    assert_close(p.gear_torque_Nm, 8.0, 0, 0);
}

static void file_units_are_converted(void **state)
{
    (void)state;
    const char *path = write_file("units.ini",
                                  "; comment\n[gearbox]\nhand = left\nrotation = ccw\n"
                                  "worm_radius_mm = 20 ; inline comment\n"
                                  "pressure_angle_deg = 14.5\nlead_angle_deg =\n"
                                  "[operation]\nworm_speed_rpm = 1800\n"
                                  "[stiffness]\nmesh_surface = sub/k.csv\nbearing_worm_z_N_per_m = 3e8\n"
                                  "[friction]\nnormal_force = elastic\n"
                                  "[simulation]\nintegrator = rk4\n");
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, path), GB_OK);
    assert_int_equal(p.hand, -1);
    assert_int_equal(p.rotation, -1);
    assert_close(p.worm_radius_m, 0.020, 0, 1e-15);
    assert_close(p.pressure_angle_rad, 14.5 * M_PI / 180, 0, 1e-15);
    assert_true(isnan(p.lead_angle_rad));
    assert_close(p.worm_speed_rad_s, 60 * M_PI, 0, 1e-15);
    assert_string_equal(p.mesh_surface, gb_test_path(tmp, "sub/k.csv"));
    assert_close(p.bearing_worm_N_per_m[2], 3e8, 0, 0);
    assert_true(isnan(p.bearing_worm_N_per_m[0]));
    assert_int_equal(p.normal_force, GB_NORMAL_ELASTIC);
    assert_int_equal(p.integrator, GB_INTEGRATOR_RK4);
}

static void every_key_round_trips_through_set_and_format(void **state)
{
    (void)state;
    size_t n = gb_params_key_count();
    assert_true(n >= 38);
    assert_null(gb_params_key_name(n));
    gb_params a, b;
    gb_params_init(&a);
    a.mesh_constant_N_per_m = 1.234567e8;
    a.lead_angle_rad = 0.0938;
    a.bearing_gear_N_per_m[1] = 7.7e7;
    snprintf(a.mesh_surface, sizeof a.mesh_surface, "/x/y.csv");
    a.worm_speed_rad_s = 2100.0 * 2 * M_PI / 60.0 + 1e-9;
    gb_params_init(&b);
    for (size_t i = 0; i < n; i++) {
        const char *key = gb_params_key_name(i);
        assert_non_null(key);
        assert_non_null(strchr(key, '.'));
        char val[GB_PATH_MAX], assign[GB_PATH_MAX + 80];
        assert_int_equal(gb_params_format(&a, key, val, sizeof val), GB_OK);
        snprintf(assign, sizeof assign, "%s = %s", key, val);
        assert_int_equal(gb_params_set(&b, assign), GB_OK);
        char back[GB_PATH_MAX];
        assert_int_equal(gb_params_format(&b, key, back, sizeof back), GB_OK);
        assert_string_equal(val, back);
    }
    /* the struct is restored bit for bit (NaN fields compare as NaN) */
    for (size_t i = 0; i < 3; i++) {
        assert_true(isnan(b.bearing_worm_N_per_m[i]));
        b.bearing_worm_N_per_m[i] = a.bearing_worm_N_per_m[i] = 0;
    }
    b.bearing_gear_N_per_m[0] = a.bearing_gear_N_per_m[0] = 0;
    b.bearing_gear_N_per_m[2] = a.bearing_gear_N_per_m[2] = 0;
    assert_memory_equal(&a, &b, sizeof a);
    assert_true(a.worm_speed_rad_s == b.worm_speed_rad_s);
    char small[2];
    assert_int_equal(gb_params_format(&a, "stiffness.mesh_surface", small, sizeof small), GB_EINVAL);
    assert_int_equal(gb_params_format(&a, "nope.key", small, sizeof small), GB_ECONFIG);
}

static void set_refuses_unknown_and_malformed(void **state)
{
    (void)state;
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_set(&p, "gearbox.colour=red"), GB_ECONFIG);
    assert_string_equal(gb_error_message(), "unknown parameter 'gearbox.colour'");
    assert_int_equal(gb_params_set(&p, "nosection=1"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "unknown parameter 'nosection'"));
    assert_int_equal(gb_params_set(&p, "friction.mu"), GB_ECONFIG);
    assert_int_equal(gb_params_set(&p, "friction.mu=abc"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "friction.mu"));
    assert_int_equal(gb_params_set(&p, "friction.mu=1e999"), GB_ECONFIG);
    assert_int_equal(gb_params_set(&p, "friction.mu=nan"), GB_ECONFIG);
    assert_int_equal(gb_params_set(&p, "gearbox.hand=up"), GB_ECONFIG);
    assert_int_equal(gb_params_set(&p, "gearbox.gear_teeth=2.5"), GB_ECONFIG);
    assert_int_equal(gb_params_set(&p, "simulation.integrator=euler"), GB_ECONFIG);
    assert_close(p.mu, 0.05, 0, 0); /* failed assignments change nothing */
    assert_int_equal(gb_params_set(&p, " friction.mu = 0.1 "), GB_OK);
    assert_close(p.mu, 0.1, 0, 0);
}

static void load_failures_name_file_line_and_key(void **state)
{
    (void)state;
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, gb_test_path(tmp, "missing.ini")), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "cannot open"));

    const char *bad = write_file("bad.ini", "[gearbox]\nhand = right\n\n[inertia]\nworm_mass_kg = heavy\n");
    assert_int_equal(gb_params_load(&p, bad), GB_ECONFIG);
    char expect[GB_PATH_MAX + 64];
    snprintf(expect, sizeof expect, "%s:5: inertia.worm_mass_kg: 'heavy' is not a number", bad);
    assert_string_equal(gb_error_message(), expect);

    const char *unk = write_file("unk.ini", "[damping]\nalpha_per_s = 1\ngamma = 2\n");
    assert_int_equal(gb_params_load(&p, unk), GB_ECONFIG);
    snprintf(expect, sizeof expect, "%s:3: unknown parameter 'damping.gamma'", unk);
    assert_string_equal(gb_error_message(), expect);

    const char *sec = write_file("sec.ini", "[motor]\nripple = 1\n");
    assert_int_equal(gb_params_load(&p, sec), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), ":2: unknown section '[motor]'"));

    const char *syn = write_file("syn.ini", "[damping]\nalpha_per_s 1\nbeta_s = x\n");
    assert_int_equal(gb_params_load(&p, syn), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), ":2: syntax error"));

    char longline[400];
    memset(longline, 'a', sizeof longline);
    memcpy(longline, "[stiffness]\nmesh_surface = ", 27);
    longline[sizeof longline - 2] = '\n';
    longline[sizeof longline - 1] = '\0';
    const char *lng = write_file("long.ini", longline);
    assert_int_equal(gb_params_load(&p, lng), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), ":2: line longer than"));
}

static void validation_catches_bad_values(void **state)
{
    (void)state;
    static const char *const bad[] = {
        "inertia.worm_mass_kg=-0.8", "inertia.gear_inertia_kgm2=0",
        "gearbox.worm_radius_mm=-1", "gearbox.pressure_angle_deg=95",
        "gearbox.lead_angle_deg=-3", "stiffness.bearing_N_per_m=0",
        "stiffness.bearing_gear_x_N_per_m=-5", "stiffness.shaft_torsional_Nm_per_rad=-1",
        "stiffness.mesh_constant_N_per_m=-1", "damping.beta_s=-1e-5", "friction.mu=-0.1",
        "friction.mu=1.5", "operation.worm_speed_rpm=-10", "simulation.rtol=0",
        "simulation.duration_s=0", "simulation.settle_s=-1", "simulation.sample_rate_Hz=0",
        "simulation.step_s=0", "simulation.duration_s=1e6",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        gb_params p;
        gb_params_init(&p);
        p.mesh_constant_N_per_m = 2e8;
        /* refused when read (out of its range) or when validated */
        int at_set = gb_params_set(&p, bad[i]) != GB_OK;
        int rc = at_set ? gb_error_code() : gb_params_validate(&p);
        if (rc != GB_ECONFIG)
            print_error("'%s' was accepted\n", bad[i]);
        assert_int_equal(rc, GB_ECONFIG);
        /* the message names the key */
        char key[64];
        snprintf(key, sizeof key, "%.*s", (int)(strchr(bad[i], '=') - bad[i]), bad[i]);
        if (strstr(gb_error_message(), key) == NULL && strstr(gb_error_message(), "simulation") == NULL)
            fail_msg("message '%s' does not name '%s'", gb_error_message(), key);
        if (at_set)
            continue;   /* p was left as it was */
        /* and the model refuses to build */
        assert_null(gb_model_create(&p));
        assert_int_equal(gb_error_code(), GB_ECONFIG);
    }
}

/* Every numeric key has a physical range: just outside either end it is refused when
 * read (naming the key, the value, the range and why), at the ends it is accepted, and
 * a struct edited past it is refused by the validation with the same message. */
static void every_numeric_key_has_a_range(void **state)
{
    (void)state;
    size_t ranged = 0;
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        const char *key = gb_params_key_name(i);
        double lo, hi;
        const char *unit;
        int rc = gb_params_range(key, &lo, &hi, &unit);
        if (rc == GB_EINVAL)
            continue;   /* a choice or a path */
        assert_int_equal(rc, GB_OK);
        assert_true(lo < hi);
        ranged++;
        double below = lo == 0.0 ? -1e-3 : lo - fabs(lo) * 1e-3;
        double above = hi + fabs(hi) * 1e-3;
        if (strstr(key, "teeth") || strstr(key, "starts") || strstr(key, "ppr")) {
            below = lo - 1;
            above = hi + 1;
        }
        const double ends[2] = { lo, hi }, outside[2] = { below, above };
        for (int e = 0; e < 2; e++) {
            gb_params p;
            gb_params_init(&p);
            char a[160];
            snprintf(a, sizeof a, "%s=%.17g", key, ends[e]);
            if (gb_params_set(&p, a) != GB_OK)
                fail_msg("'%s' refused: %s", a, gb_error_message());
            snprintf(a, sizeof a, "%s=%.17g", key, outside[e]);
            assert_int_equal(gb_params_set(&p, a), GB_ECONFIG);
            const char *m = gb_error_message();
            char want[160];
            snprintf(want, sizeof want, "%s = %.6g%s%s is outside [%g, %g]", key, outside[e],
                     unit[0] ? " " : "", unit, lo, hi);
            if (strstr(m, want) == NULL || strchr(m, '(') == NULL)
                fail_msg("'%s': message '%s' lacks '%s (why)'", a, m, want);
            assert_int_equal(gb_params_check_value(key, outside[e]), GB_ECONFIG);
            assert_int_equal(gb_params_check_value(key, ends[e]), GB_OK);
        }
    }
    /* all but the two enumerations, the integrator, the normal force, the path and the
     * two laws (operation.speed_profile, torque_profile) */
    assert_int_equal(ranged, gb_params_key_count() - 7);
    assert_int_equal(gb_params_range("stiffness.mesh_surface", NULL, NULL, NULL), GB_EINVAL);
    assert_int_equal(gb_params_range("friction.nu", NULL, NULL, NULL), GB_ECONFIG);

    /* the cases: a step of 1e-30 s (rk4 did 0 steps) and 1e-12 s (ran for ever) */
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_set(&p, "simulation.step_s=1e-30"), GB_ECONFIG);
    assert_string_equal(gb_error_message(), "simulation.step_s = 1e-30 s is outside [1e-09, 0.01] s "
                        "(the rk4 step: below 1 ns is rounding, above 10 ms misses every mesh period)");
    assert_int_equal(gb_params_set(&p, "simulation.step_s=1e-12"), GB_ECONFIG);
    p.mesh_constant_N_per_m = 2e8;
    p.step_s = 1e-30;
    assert_int_equal(gb_params_validate(&p), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "simulation.step_s = 1e-30 s is outside [1e-09, 0.01] s"));
    assert_null(gb_model_create(&p));
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    /* converted units: the ends survive mm/deg/rpm -> SI -> file units */
    gb_params_init(&p);
    p.mesh_constant_N_per_m = 2e8;
    assert_int_equal(gb_params_set(&p, "gearbox.pressure_angle_deg=5"), GB_OK);
    assert_int_equal(gb_params_set(&p, "operation.worm_speed_rpm=30000"), GB_OK);
    assert_int_equal(gb_params_set(&p, "gearbox.module_mm=0.05"), GB_OK);
    assert_int_equal(gb_params_validate(&p), GB_OK);
    /* in a file: FILE:LINE: and the same message */
    const char *f = write_file("range.ini", "[simulation]\nrtol = 1e-6\nstep_s = 1e-30\n");
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, f), GB_ECONFIG);
    char expect[GB_PATH_MAX + 64];
    snprintf(expect, sizeof expect, "%s:3: simulation.step_s = 1e-30 s is outside [1e-09, 0.01] s", f);
    assert_non_null(strstr(gb_error_message(), expect));
}

static void default_path_honours_the_environment(void **state)
{
    (void)state;
    const char *f = write_file("mine.ini", "[friction]\nmu = 0.02\n");
    setenv("GEARBENCH_PARAMS", f, 1);
    char path[GB_PATH_MAX];
    assert_int_equal(gb_params_default_path(path, sizeof path), GB_OK);
    assert_string_equal(path, f);
    setenv("GEARBENCH_PARAMS", gb_test_path(tmp, "none.ini"), 1);
    assert_int_equal(gb_params_default_path(path, sizeof path), GB_ENOINPUT);
    unsetenv("GEARBENCH_PARAMS");
}

static void missing_surface_file_fails_model_creation(void **state)
{
    (void)state;
    gb_params p;
    gb_params_init(&p);
    snprintf(p.mesh_surface, sizeof p.mesh_surface, "%s", gb_test_path(tmp, "nosurface.csv"));
    assert_null(gb_model_create(&p));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "stiffness.mesh_surface"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defaults_are_the_papers_gearbox),
        cmocka_unit_test(shipped_file_loads_and_validates),
        cmocka_unit_test(file_units_are_converted),
        cmocka_unit_test(every_key_round_trips_through_set_and_format),
        cmocka_unit_test(set_refuses_unknown_and_malformed),
        cmocka_unit_test(load_failures_name_file_line_and_key),
        cmocka_unit_test(validation_catches_bad_values),
        cmocka_unit_test(every_numeric_key_has_a_range),
        cmocka_unit_test(default_path_honours_the_environment),
        cmocka_unit_test(missing_surface_file_fails_model_creation),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
