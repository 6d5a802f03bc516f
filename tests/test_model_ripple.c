/* The motor speed ripple input of the LP model (gb_params.speed_ripple_*, model.c): the
 * motor angle driving the input shaft is Omega t + (a speed / w_r) sin(w_r t). Checked
 * through the numerical bench's own tach: the IAS of tach_worm shows a speed ripple of
 * the right amplitude and frequency (a fixed frequency and one locked to the worm), the
 * gear follows it by Z_w / Z_g, the input torque carries the inertia it accelerates,
 * df/dt of the Jacobian matches the right-hand side, and a zero ripple leaves every
 * result bit-identical. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static gb_params shipped;

static int setup(void **state)
{
    (void)state;
    char path[GB_PATH_MAX];
    snprintf(path, sizeof path, "%s/datasets/worm-gear.ini", gb_test_source_dir());
    gb_params_init(&shipped);
    return gb_params_load(&shipped, path) != GB_OK;
}

static gb_channel get(const gb_recording *rec, const char *name)
{
    gb_channel c;
    if (gb_recording_get(rec, name, &c) != GB_OK)
        fail_msg("%s", gb_error_message());
    return c;
}

/* amplitude of y(t) at frequency f, least squares on (t_i, y_i) about the mean */
static double amplitude_at(const double *t, const double *y, size_t n, double f)
{
    double mean = 0, cc = 0, ss = 0, cs = 0, yc = 0, ys = 0;
    for (size_t i = 0; i < n; i++)
        mean += y[i];
    mean /= (double)n;
    for (size_t i = 0; i < n; i++) {
        double c = cos(2 * M_PI * f * t[i]), s = sin(2 * M_PI * f * t[i]);
        cc += c * c;
        ss += s * s;
        cs += c * s;
        yc += (y[i] - mean) * c;
        ys += (y[i] - mean) * s;
    }
    double det = cc * ss - cs * cs;
    return hypot((yc * ss - ys * cs) / det, (ys * cc - yc * cs) / det);
}

/* IAS (rpm) of a tach channel of the simulated recording */
static void ias_of(const gb_recording *rec, const char *name, int ppr, double **t, double **rpm,
                   size_t *n)
{
    gb_channel c = get(rec, name);
    gb_tach_options to;
    gb_tach_options_init(&to, ppr);
    gb_tach *tach = gb_tach_from_pulses(c.data, c.length, c.sample_rate, &to);
    if (tach == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_tach_ias(tach, t, rpm, n), GB_OK);
    gb_tach_destroy(tach);
}

static void ias_shows_the_ripple(void **state)
{
    (void)state;
    /* 1200 rpm, 1 % ripple: 12 rpm on the worm, 0.4 rpm on the gear. The elapsed-time
     * IAS is the mean speed over one pulse interval dt: sinc(pi f dt) of the ripple
     * (dt = 1/500 s on the worm tape, 1/143.3 s on the gear tape). The shaft (torsion
     * mode above 10 kHz) transmits 7 and 40 Hz to well within 1e-3. */
    for (int locked = 0; locked < 2; locked++) {
        gb_params p = shipped;
        p.duration_s = 1.6;   /* the gear tach needs a whole gear revolution (1.5 s) */
        p.settle_s = 0.05;
        assert_int_equal(gb_params_set(&p, "operation.speed_ripple_pct=1"), GB_OK);
        assert_int_equal(gb_params_set(&p, locked ? "operation.speed_ripple_order=2"
                                                  : "operation.speed_ripple_hz=7"), GB_OK);
        const double f = locked ? 40.0 : 7.0;
        gb_recording *rec = NULL;
        assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
        double *t, *rpm;
        size_t n;
        ias_of(rec, "tach_worm", 25, &t, &rpm, &n);
        double x = M_PI * f / 500.0;
        assert_close(amplitude_at(t, rpm, n, f), 12.0 * sin(x) / x, 0, 3e-3);
        /* the frequency: the largest amplitude on a 0.25 Hz grid from 1 to 60 Hz,
         * away from the mesh-order harmonics (20, 40, 60 Hz) for the free ripple */
        double best = 0, at = 0;
        for (double g = 1.0; g <= 60.0; g += 0.25) {
            double a = amplitude_at(t, rpm, n, g);
            if (a > best) {
                best = a;
                at = g;
            }
        }
        assert_close(at, f, 0.25, 0);
        free(t);
        free(rpm);
        ias_of(rec, "tach_gear", 215, &t, &rpm, &n);
        double xg = M_PI * f / (215.0 * 40.0 / 60.0);
        assert_close(amplitude_at(t, rpm, n, f), 0.4 * sin(xg) / xg, 0, 5e-3);
        free(t);
        free(rpm);
        gb_recording_destroy(rec);
    }
}

static void input_torque_carries_the_inertia(void **state)
{
    (void)state;
    /* The shaft accelerates the worm and, through the mesh, the gear: torque ripple
     * J_eff a speed w_r with J_eff = J_w + J_g (Z_w / Z_g)^2 / eta, the gear's inertia
     * seen through the worm drive (efficiency eta = 0.6358 for mu 0.05: the friction
     * follows the normal force, so the dynamic torque pays it too). J_g / (900 eta) is
     * 2.6 % of J_eff, eta's share 0.9 %: the 0.3 % tolerance tells them apart. */
    gb_params p = shipped;
    p.duration_s = 1.0;
    p.settle_s = 0.05;
    p.speed_ripple_fraction = 0.01;
    p.speed_ripple_Hz = 7.0;
    gb_recording *rec = NULL;
    assert_int_equal(gb_simulate(&p, &rec, NULL, NULL), GB_OK);
    gb_channel tq = get(rec, "torque_worm");
    double *t = malloc(tq.length * sizeof *t);
    for (size_t i = 0; i < tq.length; i++)
        t[i] = (double)i / tq.sample_rate;
    double phi = p.pressure_angle_rad, lam = atan(p.gear_radius_m / (30 * p.worm_radius_m));
    double eta = (cos(phi) - p.mu * tan(lam)) / (cos(phi) + p.mu / tan(lam));
    double jeff = p.worm_inertia_kgm2 + p.gear_inertia_kgm2 / (900.0 * eta);
    double want = jeff * 0.01 * p.worm_speed_rad_s * 2 * M_PI * 7.0;
    assert_close(amplitude_at(t, tq.data, tq.length, 7.0), want, 0, 3e-3);
    free(t);
    gb_recording_destroy(rec);
}

static void jacobian_dfdt_matches_the_rhs(void **state)
{
    (void)state;
    /* constant mesh stiffness: the only explicit time dependence is the ripple */
    gb_params p = shipped;
    p.mesh_constant_N_per_m = 2e8;
    p.speed_ripple_fraction = 0.02;
    p.speed_ripple_Hz = 30.0;
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    double u[GB_NDOF], y[GB_NSTATE] = {0};
    assert_int_equal(gb_model_statics(m, u, NULL, NULL), GB_OK);
    memcpy(y, u, sizeof u);
    y[GB_NDOF + 3] = 0.3;
    double J[GB_NSTATE * GB_NSTATE], dfdt[GB_NSTATE], fp[GB_NSTATE], fm[GB_NSTATE];
    const double t = 0.0123, h = 1e-6;
    assert_int_equal(gb_model_jacobian(t, y, J, dfdt, m), GB_OK);
    gb_model_rhs(t + h, y, fp, m);
    gb_model_rhs(t - h, y, fm, m);
    /* central difference: error (h^2 / 6) f''' = (w_r h)^2 / 6 relative = 6e-9 */
    for (int i = 0; i < GB_NSTATE; i++)
        assert_close(dfdt[i], (fp[i] - fm[i]) / (2 * h), 1e-9 * fabs(dfdt[GB_NDOF + 3]), 1e-6);
    assert_true(fabs(dfdt[GB_NDOF + 3]) > 1.0);
    /* the state report: totals are the rippling nominal motion plus u (rho = (a / w_r)
     * sin(w_r t), a = 2 % of the speed), the acceleration of u is the rhs, and the input
     * torque is the shaft's twist u_w, as without a ripple */
    gb_model_state s;
    double f[GB_NSTATE];
    gb_model_rhs(t, y, f, m);
    gb_model_evaluate(m, t, y, &s);
    double a = 0.02 * p.worm_speed_rad_s, wr = 2 * M_PI * 30.0, cr = p.rotation;
    assert_close(s.q[3], y[3] + cr * (p.worm_speed_rad_s * t + a / wr * sin(wr * t)), 0, 1e-14);
    assert_close(s.qdot[3], y[GB_NDOF + 3] + cr * (p.worm_speed_rad_s + a * cos(wr * t)), 0, 1e-14);
    assert_close(s.qddot[3], f[GB_NDOF + 3] - cr * a * wr * sin(wr * t), 0, 1e-12);
    assert_close(s.input_torque, -cr * s.bearing[3], 0, 1e-15);
    assert_close(s.bearing[3], p.shaft_torsional_Nm_per_rad * (y[3] + p.beta_s * y[GB_NDOF + 3]),
                 0, 1e-12);
    gb_model_destroy(m);
}

static void zero_ripple_is_bit_identical(void **state)
{
    (void)state;
    /* a frequency without an amplitude, or an amplitude of 0 with an order, changes
     * nothing: the same bytes in every channel */
    gb_params a = shipped;
    a.duration_s = 0.2;
    a.settle_s = 0.02;
    gb_params b = a, c = a;
    b.speed_ripple_Hz = 7.0;
    c.speed_ripple_order = 3.0;
    gb_recording *ra = NULL, *rb = NULL, *rc = NULL;
    assert_int_equal(gb_simulate(&a, &ra, NULL, NULL), GB_OK);
    assert_int_equal(gb_simulate(&b, &rb, NULL, NULL), GB_OK);
    assert_int_equal(gb_simulate(&c, &rc, NULL, NULL), GB_OK);
    assert_int_equal(gb_recording_count(ra), gb_recording_count(rb));
    for (size_t k = 0; k < gb_recording_count(ra); k++) {
        gb_channel x, y, z;
        gb_recording_channel(ra, k, &x);
        gb_recording_channel(rb, k, &y);
        gb_recording_channel(rc, k, &z);
        assert_int_equal(x.length, y.length);
        assert_memory_equal(x.data, y.data, x.length * sizeof *x.data);
        assert_memory_equal(x.data, z.data, x.length * sizeof *x.data);
    }
    /* and a ripple does change them */
    gb_params d = b;
    d.speed_ripple_fraction = 1e-4;
    gb_recording *rd = NULL;
    assert_int_equal(gb_simulate(&d, &rd, NULL, NULL), GB_OK);
    gb_channel x = get(ra, "torque_worm"), w = get(rd, "torque_worm");
    assert_true(memcmp(x.data, w.data, x.length * sizeof *x.data) != 0);
    gb_recording_destroy(ra);
    gb_recording_destroy(rb);
    gb_recording_destroy(rc);
    gb_recording_destroy(rd);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ias_shows_the_ripple),
        cmocka_unit_test(input_torque_carries_the_inertia),
        cmocka_unit_test(jacobian_dfdt_matches_the_rhs),
        cmocka_unit_test(zero_ripple_is_bit_identical),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
