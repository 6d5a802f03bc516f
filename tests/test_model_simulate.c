/* The numerical bench (docs/model.md): the recording's channels, units, rates, ppr and
 * meta; the mesh frequency of mesh_force is Z_w times the worm speed (for 1- and 2-start
 * worms); the tach pulse trains count ppr edges per revolution of each shaft in all four
 * hand/rotation cases; angles, te and bearing means agree with the nominal motion and the
 * statics; and the measurement chain on the simulated recording finds the same mesh-order
 * amplitude as a synchronous DFT of the model's own samples. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"

#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


static void params_surface(gb_params *p, int hand, int rot, double rpm)
{
    gb_params_init(p);
    p->hand = hand;
    p->rotation = rot;
    p->worm_speed_rad_s = rpm * 2 * M_PI / 60;
    p->beta_s = 1e-5;
    p->settle_s = 0.05;
    p->duration_s = 1.0;
    snprintf(p->mesh_surface, sizeof p->mesh_surface, "%s", gb_test_harmonic_surface_path());
}

static gb_channel get(const gb_recording *rec, const char *name)
{
    gb_channel c;
    if (gb_recording_get(rec, name, &c) != GB_OK)
        fail_msg("%s", gb_error_message());
    return c;
}

static size_t rising_edges(const gb_channel *c)
{
    size_t n = 0;
    for (size_t i = 1; i < c->length; i++)
        n += c->data[i - 1] < 2.5 && c->data[i] >= 2.5;
    return n;
}

static void recording_layout(void **state)
{
    (void)state;
    gb_params p;
    params_surface(&p, 1, 1, 1200);
    p.duration_s = 0.2;
    gb_recording *rec = NULL;
    assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
    assert_non_null(rec);
    static const char *const names[] = {
        "bearing_worm_x", "bearing_worm_y", "bearing_worm_z", "bearing_gear_x",
        "bearing_gear_y", "bearing_gear_z", "theta_worm", "theta_gear", "te",
        "mesh_force", "torque_worm", "tach_worm", "tach_gear"};
    static const char *const units[] = {"N", "N", "N", "N", "N", "N", "rad", "rad",
                                        "m", "N", "N m", "V", "V"};
    assert_int_equal(gb_recording_count(rec), 13);
    for (int i = 0; i < 13; i++) {
        gb_channel c = get(rec, names[i]);
        assert_int_equal(c.length, 5120);
        assert_close(c.sample_rate, 25600, 0, 0);
        assert_string_equal(c.unit, units[i]);
        for (size_t k = 0; k < c.length; k++)
            assert_true(isfinite(c.data[k]));
    }
    assert_int_equal(get(rec, "tach_worm").ppr, 25);
    assert_int_equal(get(rec, "tach_gear").ppr, 215);
    assert_int_equal(get(rec, "te").ppr, 0);
    double v;
    assert_int_equal(gb_recording_get_meta_number(rec, "speed_rpm", &v), GB_OK);
    assert_close(v, 1200, 0, 1e-12);
    assert_int_equal(gb_recording_get_meta_number(rec, "torque_Nm", &v), GB_OK);
    assert_close(v, 8, 0, 0);
    assert_int_equal(gb_recording_get_meta_number(rec, "worm_starts", &v), GB_OK);
    assert_close(v, 1, 0, 0);
    const char *s;
    assert_int_equal(gb_recording_get_meta_string(rec, "integrator", &s), GB_OK);
    assert_string_equal(s, "radau5"); /* the default integrator */
    /* theta_worm is the total angle: Omega t from the start of the simulation */
    gb_channel th = get(rec, "theta_worm");
    double om = 1200 * 2 * M_PI / 60;
    assert_close(th.data[0], om * 0.05, 1e-4, 0);
    assert_close(th.data[5119], om * (0.05 + 5119 / 25600.0), 1e-4, 0);
    gb_channel tg = get(rec, "theta_gear");
    assert_close(tg.data[5119], -om / 30 * (0.05 + 5119 / 25600.0), 1e-3, 0);
    /* te and bearings: means at the statics */
    double q[8], F;
    assert_int_equal(gb_statics(&p, q, &F, NULL), GB_OK);
    gb_channel by = get(rec, "bearing_gear_y");
    double mean = 0;
    for (size_t k = 0; k < by.length; k++)
        mean += by.data[k] / (double)by.length;
    assert_close(mean, 1e8 * q[5], 0, 1e-4);
    gb_channel fm = get(rec, "mesh_force");
    mean = 0;
    for (size_t k = 0; k < fm.length; k++)
        mean += fm.data[k] / (double)fm.length;
    assert_close(mean, F, 0, 1e-4);
    gb_recording_destroy(rec);
}

/* Single-sided amplitude spectrum of x[n] (mean removed) into amp[n/2 + 1]. */
static void amplitude_spectrum(const double *x, size_t n, double *amp)
{
    double *in = fftw_malloc(n * sizeof *in);
    fftw_complex *out = fftw_malloc((n / 2 + 1) * sizeof *out);
    fftw_plan plan = fftw_plan_dft_r2c_1d((int)n, in, out, FFTW_ESTIMATE);
    double mean = 0;
    for (size_t i = 0; i < n; i++)
        mean += x[i] / (double)n;
    for (size_t i = 0; i < n; i++)
        in[i] = x[i] - mean;
    fftw_execute(plan);
    for (size_t k = 0; k <= n / 2; k++)
        amp[k] = 2 * cabs(out[k]) / (double)n; /* complex.h first: C99 fftw_complex */
    fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(out);
}

static void mesh_frequency_is_zw_times_worm_speed(void **state)
{
    (void)state;
    for (int zw = 1; zw <= 2; zw++) {
        gb_params p;
        params_surface(&p, 1, 1, 1800);
        p.worm_starts = zw;
        p.gear_teeth = 30 * zw; /* same ratio of radii: same lead angle */
        gb_recording *rec = NULL;
        assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
        const char *names[2] = {"mesh_force", "te"};
        for (int c = 0; c < 2; c++) {
            gb_channel ch = get(rec, names[c]);
            /* 1 s record: 1 Hz bins; the worm turns at 30 rev/s, the mesh at 30 Z_w Hz */
            size_t nb = ch.length / 2 + 1, fm = 30 * (size_t)zw;
            double *amp = malloc(nb * sizeof *amp);
            amplitude_spectrum(ch.data, ch.length, amp);
            double on = 0, off = 0;
            for (size_t k = 1; k < nb; k++) {
                if (k % fm == 0)
                    on = fmax(on, amp[k]);
                else
                    off = fmax(off, amp[k]);
            }
            /* everything lives on the mesh harmonics (for a 2-start worm nothing at the
             * worm's own 30 Hz); the floor elsewhere is the solver's error, ~1e-7 of the
             * 190 N mean with rtol 1e-6 */
            if (!(on > 100 * off))
                fail_msg("%s, Z_w %d: largest mesh harmonic %g, largest elsewhere %g",
                         names[c], zw, on, off);
            assert_true(amp[fm] > 50 * off);
            free(amp);
        }
        gb_recording_destroy(rec);
    }
}

static void tach_counts_ppr_per_revolution_in_all_cases(void **state)
{
    (void)state;
    static const int hands[4] = {1, 1, -1, -1}, rots[4] = {1, -1, 1, -1};
    for (int c = 0; c < 4; c++) {
        gb_params p;
        params_surface(&p, hands[c], rots[c], 1800);
        p.duration_s = 1.0; /* 30 worm revolutions, 1 gear revolution */
        p.settle_s = 0.0;
        gb_recording *rec = NULL;
        assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
        gb_channel w = get(rec, "tach_worm"), g = get(rec, "tach_gear");
        size_t ew = rising_edges(&w), eg = rising_edges(&g);
        assert_true(ew >= 30 * 25 - 1 && ew <= 30 * 25 + 1);
        assert_true(eg >= 215 - 1 && eg <= 215 + 1);
        /* the first rising edge of stripe 0 is at zero angle along the rotation: it comes
         * at the very start, since the shafts start at zero */
        size_t first = 0;
        for (size_t i = 1; i < w.length && first == 0; i++)
            if (w.data[i - 1] < 2.5 && w.data[i] >= 2.5)
                first = i;
        double edge_spacing = 25600.0 / (30.0 * 25); /* samples */
        assert_true((double)first < edge_spacing + 2);
        gb_recording_destroy(rec);
    }
}

typedef struct dft_acc {
    double f;
    double complex c;
    size_t n;
} dft_acc;

static int dft_observer(const gb_model_state *s, void *user)
{
    dft_acc *a = user;
    a->c += s->bearing_gear[1] * cexp(-I * 2 * M_PI * a->f * s->t);
    a->n++;
    return 0;
}

static void chain_on_the_simulation_finds_the_models_amplitude(void **state)
{
    (void)state;
    gb_params p;
    params_surface(&p, 1, 1, 1200);
    gb_recording *rec = NULL;
    dft_acc a = {.f = 20.0};
    assert_int_equal(gb_simulate_observe(&p, dft_observer, &a, &rec, NULL, NULL), GB_OK);
    double direct = 2 * cabs(a.c) / (double)a.n;
    gb_chain_options opt;
    gb_chain_options_init(&opt);
    opt.tach = "tach_worm";
    const char *chs[] = {"bearing_gear_y"};
    opt.channels = chs;
    opt.n_channels = 1;
    opt.mesh_order = 1;
    gb_chain_result *res = gb_chain_run(rec, &opt);
    if (res == NULL)
        fail_msg("%s", gb_error_message());
    assert_close(res->mean_rpm, 1200, 0, 1e-4);
    assert_true(res->revolutions >= 15);
    assert_close(res->channels[0].index, direct, 0, 5e-3);
    gb_chain_result_destroy(res);
    gb_recording_destroy(rec);
}

static void rk4_recording_and_zero_speed(void **state)
{
    (void)state;
    gb_params p;
    params_surface(&p, 1, 1, 1200);
    p.duration_s = 0.05;
    p.integrator = GB_INTEGRATOR_RK4;
    p.step_s = 1e-5; /* rounded down to 1/25600 / 4 */
    gb_recording *rec = NULL;
    assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
    double h;
    assert_int_equal(gb_recording_get_meta_number(rec, "step_s", &h), GB_OK);
    assert_close(h, 1.0 / 25600 / 4, 0, 1e-12);
    gb_recording_destroy(rec);
    /* a shaft at rest: no pulses, no tach channels */
    p.worm_speed_rad_s = 0;
    p.integrator = GB_INTEGRATOR_CVODE;
    assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
    assert_int_equal(gb_recording_find(rec, "tach_worm"), -1);
    assert_int_equal(gb_recording_count(rec), 11);
    gb_recording_destroy(rec);
    /* bad parameters: no recording */
    p.sample_rate_Hz = -1;
    rec = (gb_recording *)&p;
    assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_ECONFIG);
    assert_null(rec);
}

typedef struct mean_acc {
    double torque, bearing[6];
    size_t n;
} mean_acc;

static int mean_observer(const gb_model_state *s, void *user)
{
    mean_acc *a = user;
    a->torque += s->input_torque;
    for (int i = 0; i < 3; i++) {
        a->bearing[i] += s->bearing_worm[i];
        a->bearing[3 + i] += s->bearing_gear[i];
    }
    a->n++;
    return 0;
}

/* The shipped parameters with the shipped FE-derived surface (datasets/). */
static void shipped_gearbox(void **state)
{
    (void)state;
    char path[GB_PATH_MAX];
    assert_int_equal(gb_params_default_path(path, sizeof path), GB_OK);
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, path), GB_OK);
    p.duration_s = 0.25;
    p.settle_s = 0.05;
    mean_acc a = {0};
    assert_int_equal(gb_simulate_observe(&p, mean_observer, &a, NULL, NULL, NULL), GB_OK);
    double lam = atan(45.2 / 480.0), c = cos(20.0 * M_PI / 180.0);
    double eta = (c - 0.05 * tan(lam)) / (c + 0.05 / tan(lam));
    assert_close(8.0 / 30.0 / (a.torque / (double)a.n), eta, 1e-6, 0);
    double q[8];
    assert_int_equal(gb_statics(&p, q, NULL, NULL), GB_OK);
    for (int i = 0; i < 3; i++) {
        assert_close(a.bearing[i] / (double)a.n, 1e8 * q[i], 1e-3, 1e-5);
        assert_close(a.bearing[3 + i] / (double)a.n, 1e8 * q[4 + i], 1e-3, 1e-5);
    }
    /* the surface's analytic derivatives agree with the model's finite differences */
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    double y[16] = {0}, J[256], dfdt[16];
    memcpy(y, q, sizeof q);
    y[8 + 3] = 0.2;
    y[8 + 7] = -0.01;
    for (int k = 0; k < 5; k++) {
        double t = 0.0123 + 0.0071 * k;
        gb_model_jacobian(t, y, J, dfdt, m);
        for (int j = 0; j < 8; j++) {
            double h = j == 3 || j == 7 ? 1e-9 : 1e-11, yp[16], ym[16], fp[16], fm[16];
            memcpy(yp, y, sizeof yp);
            memcpy(ym, y, sizeof ym);
            yp[j] += h;
            ym[j] -= h;
            gb_model_rhs(t, yp, fp, m);
            gb_model_rhs(t, ym, fm, m);
            for (int i = 8; i < 16; i++)
                assert_close(J[i * 16 + j], (fp[i] - fm[i]) / (2 * h),
                             1e-6 * fabs(J[i * 16 + i - 8]) + 1e-9, 1e-4);
        }
    }
    gb_model_destroy(m);
    /* the paper's rk4 step is refused here too */
    assert_int_equal(gb_rk4_check(&p, 1e-5, NULL, NULL, 0), GB_EUNSTABLE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(recording_layout),
        cmocka_unit_test(mesh_frequency_is_zw_times_worm_speed),
        cmocka_unit_test(tach_counts_ppr_per_revolution_in_all_cases),
        cmocka_unit_test(chain_on_the_simulation_finds_the_models_amplitude),
        cmocka_unit_test(rk4_recording_and_zero_speed),
        cmocka_unit_test(shipped_gearbox),
    };
    return cmocka_run_group_tests(tests, gb_test_harmonic_surface_setup,
                                  gb_test_harmonic_surface_teardown);
}
