/* The radau5 integrator (src/model/radau5.c, docs/model.md "Integrators"): energy is
 * conserved without dissipation at tight tolerances (through contact loss: in
 * test_model_dynamics.c, with CVODE's); on a
 * surface with pitch cells, in all four hand/rotation cases and for a 2-start worm, and
 * with a motor speed ripple (no cell edges to predict), the mesh-order amplitude agrees
 * with CVODE at a tight tolerance; on the shipped gearbox it does so in fewer steps than
 * CVODE at the same tolerances, and its 25.6 kHz samples stay close to the reference;
 * the parameter and the configuration errors; the factored Jacobian (diagonal plus rank
 * two) it solves with is the dense one. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"
#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"
/* the factored Jacobian radau5 solves with is internal to src/model */
#include "../src/model/model_internal.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const int HANDS[4] = {1, 1, -1, -1};
static const int ROTS[4] = {1, -1, 1, -1};

/* ---- energy ----------------------------------------------------------------------- */

static void free_params(gb_params *p)
{
    gb_params_init(p);
    p->mesh_constant_N_per_m = 2e8;
    p->worm_speed_rad_s = 0;
    p->alpha_per_s = 0;
    p->beta_s = 0;
    p->mu = 0;
}

static void energy_is_conserved_without_dissipation(void **state)
{
    (void)state;
    gb_params p;
    free_params(&p);
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    gb_stepper_options opt = {.integrator = GB_INTEGRATOR_RADAU5, .rtol = 1e-11, .atol = 1e-20};
    gb_stepper *st = gb_stepper_create(m, &opt);
    assert_non_null(st);
    double q[8], y0[16] = {0}, ys[16] = {0}, y[16];
    assert_int_equal(gb_model_statics(m, q, NULL, NULL), GB_OK);
    static const double du[8] = {3e-8, -2e-8, 1e-8, 2e-6, -1e-8, 2e-8, 1.5e-8, -4e-6};
    for (int i = 0; i < 8; i++) {
        y0[i] = q[i] + du[i];
        ys[i] = q[i];
    }
    y0[8 + 3] = 0.05;
    double e_static = gb_model_energy(m, 0, ys), e0 = gb_model_energy(m, 0, y0);
    assert_int_equal(gb_stepper_reset(st, 0, y0), GB_OK);
    /* Radau IIA damps an undamped oscillation (|R(i w h)| < 1): little at this tolerance */
    for (int k = 1; k <= 10; k++) {
        assert_int_equal(gb_stepper_advance(st, 1e-3 * k, y), GB_OK);
        assert_close(gb_model_energy(m, 1e-3 * k, y) - e_static, e0 - e_static, 0, 1e-6);
    }
    gb_stepper_destroy(st);
    gb_model_destroy(m);
}

/* ---- the factored Jacobian ------------------------------------------------------------ */

/* diag(a) + U P^T and diag(b) + U Q^T against gb_model_jacobian's lower blocks, in contact
 * (on the surface, both normal-force choices, all four cases, with and without
 * friction) and with the teeth apart. */
static void factored_jacobian_is_the_dense_one(void **state)
{
    (void)state;
    for (int c = 0; c < 16; c++) {
        gb_params p;
        gb_params_init(&p);
        p.hand = HANDS[c % 4];
        p.rotation = ROTS[c % 4];
        p.normal_force = (c / 4) % 2 ? GB_NORMAL_ELASTIC : GB_NORMAL_TOTAL;
        p.mu = c >= 8 ? 0.0 : 0.05;
        snprintf(p.mesh_surface, sizeof p.mesh_surface, "%s", gb_test_harmonic_surface_path());
        gb_model *m = gb_model_create(&p);
        assert_non_null(m);
        double q[8], y[16];
        assert_int_equal(gb_model_statics(m, q, NULL, NULL), GB_OK);
        for (int apart = 0; apart < 2; apart++) {
            for (int i = 0; i < 8; i++) {
                y[i] = (apart ? -1.0 : 1.0) * q[i] + 1e-8 * (i + 1) * (i % 2 ? -1 : 1);
                y[8 + i] = 1e-3 * (i - 3.5);
            }
            double t = 0.0137, J[256], v[8], d = 0;
            gb_model_mesh_vector(m, v);
            for (int i = 0; i < 8; i++)
                d += v[i] * y[i];
            assert_true(apart ? d < 0 : d > 0);
            assert_int_equal(gb_model_jacobian(t, y, J, NULL, m), GB_OK);
            gb_model_jac_factors F;
            gb_model_jacobian_factors(m, gb_model_pitch_at(m, t, y[3]), y, &F);
            for (int i = 0; i < 8; i++) {
                const double *row = J + (8 + i) * 16;
                double scale = 0;
                for (int j = 0; j < 16; j++)
                    scale = fmax(scale, fabs(row[j]));
                for (int j = 0; j < 8; j++) {
                    double a = F.U[i][0] * F.P[j][0] + F.U[i][1] * F.P[j][1] + (i == j ? F.a[i] : 0);
                    double b = F.U[i][0] * F.Q[j][0] + F.U[i][1] * F.Q[j][1] + (i == j ? F.b[i] : 0);
                    assert_close(a, row[j], 1e-14 * scale, 0);
                    assert_close(b, row[8 + j], 1e-14 * scale, 0);
                }
                /* the upper blocks are [0, I] */
                for (int j = 0; j < 16; j++)
                    assert_true(J[i * 16 + j] == (j == 8 + i ? 1.0 : 0.0));
            }
        }
        gb_model_destroy(m);
    }
}

/* ---- agreement with CVODE ------------------------------------------------------------ */

typedef struct acc {
    double f;
    double complex c;
    size_t n;
    double *samples;
} acc;

static int observer(const gb_model_state *s, void *user)
{
    acc *a = user;
    a->c += s->bearing_gear[1] * cexp(-I * 2 * M_PI * a->f * s->t);
    if (a->samples)
        a->samples[a->n] = s->bearing_gear[1];
    a->n++;
    return 0;
}

/* The mesh-order amplitude of bearing_gear_y (N); samples[] (may be NULL) gets them all. */
static double amplitude(const gb_params *p, double *samples)
{
    acc a = {.f = p->worm_speed_rad_s / (2 * M_PI) * p->worm_starts, .samples = samples};
    assert_int_equal(gb_simulate_observe(p, observer, &a, NULL, NULL, NULL), GB_OK);
    return 2 * cabs(a.c) / (double)a.n;
}

static void agrees_with_cvode_on_pitch_cells_in_all_cases(void **state)
{
    (void)state;
    for (int c = 0; c < 5; c++) {
        gb_params p;
        gb_params_init(&p);
        p.hand = HANDS[c % 4];
        p.rotation = ROTS[c % 4];
        if (c == 4)
            p.worm_starts = 2;
        snprintf(p.mesh_surface, sizeof p.mesh_surface, "%s", gb_test_harmonic_surface_path());
        p.settle_s = 0.03;
        p.duration_s = 0.1;
        gb_params ref = p;
        ref.integrator = GB_INTEGRATOR_CVODE; /* the reference: CVODE, tight */
        ref.rtol = 1e-10;
        ref.atol = 1e-18;
        p.integrator = GB_INTEGRATOR_RADAU5;
        double a = amplitude(&p, NULL), r = amplitude(&ref, NULL);
        assert_true(r > 1e-3);
        assert_close(a, r, 0, 1e-4);
    }
}

static void agrees_with_cvode_under_a_speed_ripple(void **state)
{
    (void)state;
    gb_params p;
    gb_params_init(&p);
    snprintf(p.mesh_surface, sizeof p.mesh_surface, "%s", gb_test_harmonic_surface_path());
    p.speed_ripple_fraction = 0.02;
    p.speed_ripple_order = 1;
    p.settle_s = 0.03;
    p.duration_s = 0.1;
    gb_params ref = p;
    ref.integrator = GB_INTEGRATOR_CVODE; /* the reference: CVODE, tight */
    ref.rtol = 1e-10;
    ref.atol = 1e-18;
    p.integrator = GB_INTEGRATOR_RADAU5;
    assert_close(amplitude(&p, NULL), amplitude(&ref, NULL), 0, 1e-4);
}

static double steps_of(const gb_params *p)
{
    gb_recording *rec = NULL;
    assert_int_equal(gb_simulate(p, &rec, NULL, NULL), GB_OK);
    double steps = 0;
    const char *name = NULL;
    assert_int_equal(gb_recording_get_meta_number(rec, "solver_steps", &steps), GB_OK);
    assert_int_equal(gb_recording_get_meta_string(rec, "integrator", &name), GB_OK);
    assert_string_equal(name, gb_integrator_name(p->integrator));
    gb_recording_destroy(rec);
    return steps;
}

static void shipped_gearbox_in_fewer_steps_than_cvode(void **state)
{
    (void)state;
    char path[GB_PATH_MAX];
    assert_int_equal(gb_params_default_path(path, sizeof path), GB_OK);
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, path), GB_OK);
    /* p: the shipped gearbox on CVODE (the shipped file's integrator is radau5 since
     * it became the default), against which radau5 is measured */
    p.integrator = GB_INTEGRATOR_CVODE;
    p.settle_s = 0.05;
    p.duration_s = 0.1;
    size_t n = (size_t)llround(p.duration_s * p.sample_rate_Hz);
    double *s_ref = malloc(n * sizeof *s_ref), *s_rad = malloc(n * sizeof *s_rad);
    assert_non_null(s_ref);
    assert_non_null(s_rad);
    gb_params ref = p;
    ref.rtol = 1e-10;
    ref.atol = 1e-18;
    gb_params rad = p;
    rad.integrator = GB_INTEGRATOR_RADAU5;
    double r = amplitude(&ref, s_ref), a = amplitude(&rad, s_rad);
    assert_true(r > 1e-4);
    assert_close(a, r, 0, 1e-4);
    /* every 25.6 kHz sample: the rms error within 1 % of the ripple's rms */
    double mean = 0, se = 0, sr = 0;
    for (size_t j = 0; j < n; j++)
        mean += s_ref[j] / (double)n;
    for (size_t j = 0; j < n; j++) {
        se += (s_rad[j] - s_ref[j]) * (s_rad[j] - s_ref[j]);
        sr += (s_ref[j] - mean) * (s_ref[j] - mean);
    }
    assert_true(sqrt(se / sr) < 1e-2);
    free(s_ref);
    free(s_rad);
    /* same tolerances: fewer than half CVODE's steps (about 3.6k vs 9.4k per 1.1 s) */
    assert_true(steps_of(&rad) < 0.5 * steps_of(&p));
}

/* ---- configuration ---------------------------------------------------------------------- */

static void parameter_and_configuration_errors(void **state)
{
    (void)state;
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_set(&p, "simulation.integrator=radau5"), GB_OK);
    assert_int_equal(p.integrator, GB_INTEGRATOR_RADAU5);
    char buf[32];
    assert_int_equal(gb_params_format(&p, "simulation.integrator", buf, sizeof buf), GB_OK);
    assert_string_equal(buf, "radau5");
    assert_string_equal(gb_integrator_name(GB_INTEGRATOR_CVODE), "cvode");
    assert_string_equal(gb_integrator_name(GB_INTEGRATOR_RK4), "rk4");
    assert_string_equal(gb_integrator_name((gb_integrator_kind)7), "?");
    assert_int_equal(gb_params_set(&p, "simulation.integrator=radau"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "radau5"));

    p.mesh_constant_N_per_m = 2e8;
    assert_int_equal(gb_params_validate(&p), GB_OK);
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    gb_stepper_options opt = {.integrator = GB_INTEGRATOR_RADAU5, .rtol = 0, .atol = 1e-12};
    assert_null(gb_stepper_create(m, &opt));
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    opt.rtol = 1e-6;
    gb_stepper *st = gb_stepper_create(m, &opt);
    assert_non_null(st);
    double y[16] = {0};
    /* not reset yet */
    assert_int_equal(gb_stepper_advance(st, 1e-3, y), GB_EINVAL);
    y[3] = NAN;
    assert_int_equal(gb_stepper_reset(st, 0, y), GB_EINVAL);
    y[3] = 0;
    assert_int_equal(gb_stepper_reset(st, 0, y), GB_OK);
    assert_int_equal(gb_stepper_advance(st, 0, y), GB_OK);   /* the start itself */
    assert_int_equal(gb_stepper_advance(st, 1e-3, y), GB_OK);
    assert_int_equal(gb_stepper_advance(st, 5e-4, y), GB_EINVAL);   /* backwards */
    long steps = 0, nfe = 0;
    gb_stepper_stats(st, &steps, &nfe);
    assert_true(steps > 0 && nfe > steps);
    gb_stepper_destroy(st);
    gb_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(energy_is_conserved_without_dissipation),
        cmocka_unit_test(factored_jacobian_is_the_dense_one),
        cmocka_unit_test(agrees_with_cvode_on_pitch_cells_in_all_cases),
        cmocka_unit_test(agrees_with_cvode_under_a_speed_ripple),
        cmocka_unit_test(shipped_gearbox_in_fewer_steps_than_cvode),
        cmocka_unit_test(parameter_and_configuration_errors),
    };
    return cmocka_run_group_tests(tests, gb_test_harmonic_surface_setup,
                                  gb_test_harmonic_surface_teardown);
}
