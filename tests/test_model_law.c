/* Speed and torque laws of the LP model (docs/model.md "Speed and torque laws",
 * src/model/law.c, model.c) and its Campbell diagram (docs/campbell.md, campbell.c),
 * against closed forms: a ramp's value, slope and integral (the motor angle
 * w0 t + (w1 - w0) t^2 / 2T) and the end values held; a CSV profile read and
 * interpolated linearly, its integral piecewise quadratic; every malformed law refused
 * with its code and a message naming the place; the model's motor angle, total worm
 * angle and statics under a law (the statics at the law's first torque); df/dt of the
 * Jacobian under both laws against central differences of the right-hand side; the
 * Campbell crossings against rpm = 60 f / k (constant torque) and against modes
 * recomputed at the crossing's own torque (a torque law). */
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

static gb_params shipped;

static int setup(void **state)
{
    (void)state;
    char path[GB_PATH_MAX];
    snprintf(path, sizeof path, "%s/datasets/worm-gear.ini", gb_test_source_dir());
    gb_params_init(&shipped);
    return gb_params_load(&shipped, path) != GB_OK;
}

static void ramp_closed_form(void **state)
{
    (void)state;
    gb_law *L = gb_law_create(GB_LAW_SPEED, "ramp:600:3000:10");
    assert_non_null(L);
    const double a = (3000.0 - 600.0) / 10.0;
    for (double t = -2.0; t <= 12.0; t += 0.37) {
        double v = t < 0 ? 600.0 : t > 10 ? 3000.0 : 600.0 + a * t;
        assert_close(gb_law_value(L, t), v, 1e-12, 1e-14);
        assert_close(gb_law_slope(L, t), t < 0 || t > 10 ? 0.0 : a, 1e-12, 0);
        /* from 0: 600 t + a t^2 / 2 inside, linear continuations outside */
        double I = t < 0 ? 600.0 * t
                   : t > 10 ? 600.0 * 10 + a * 50.0 + 3000.0 * (t - 10)
                            : 600.0 * t + 0.5 * a * t * t;
        assert_close(gb_law_integral(L, 0.0, t), I, 1e-9, 1e-14);
    }
    assert_int_equal(gb_law_get_kind(L), GB_LAW_SPEED);
    const double *t, *v;
    assert_int_equal(gb_law_points(L, &t, &v), 2);
    assert_true(t[0] == 0.0 && t[1] == 10.0 && v[0] == 600.0 && v[1] == 3000.0);
    gb_law_destroy(L);
    gb_law_destroy(NULL);
    /* "RAMP:" any case; a coast-down; torque ramps may be negative */
    L = gb_law_create(GB_LAW_SPEED, "RAMP:3000:600:4");
    assert_non_null(L);
    assert_close(gb_law_value(L, 1.0), 2400.0, 1e-12, 0);
    gb_law_destroy(L);
    L = gb_law_create(GB_LAW_TORQUE, "ramp:-5:12:2");
    assert_non_null(L);
    assert_close(gb_law_value(L, 1.0), 3.5, 1e-12, 0);
    gb_law_destroy(L);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void profile_file_read_and_interpolated(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    const char *path = gb_test_path(dir, "profile.csv");
    write_file(path, "time_s,rpm\n# a run-up with a dwell\n0, 1000\n\n2,2000\n3 ,2000\n5,1500\n");
    gb_law *L = gb_law_create(GB_LAW_SPEED, path);
    if (L == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_law_points(L, NULL, NULL), 4);
    assert_close(gb_law_value(L, -1.0), 1000.0, 0, 0);
    assert_close(gb_law_value(L, 1.0), 1500.0, 1e-12, 0);
    assert_close(gb_law_value(L, 2.5), 2000.0, 1e-12, 0);
    assert_close(gb_law_value(L, 4.0), 1750.0, 1e-12, 0);
    assert_close(gb_law_value(L, 9.0), 1500.0, 0, 0);
    assert_close(gb_law_slope(L, 4.0), -250.0, 1e-12, 0);
    /* exact integral: trapezoids of the segments, piecewise quadratic inside */
    assert_close(gb_law_integral(L, 0, 5), 3000.0 + 2000.0 + 3500.0, 1e-9, 0);
    assert_close(gb_law_integral(L, 0.5, 1.5), 1500.0, 1e-9, 0);   /* symmetric about 1 s */
    assert_close(gb_law_integral(L, 4, 6), 0.5 * (1750.0 + 1500.0) + 1500.0, 1e-9, 0);
    /* Simpson on a fine grid agrees (quadratic pieces: exact up to rounding) */
    double s = 0, h = 1e-3;
    for (int i = 0; i < 7000; i++) {
        double t0 = -1.0 + i * h;
        s += h / 6 * (gb_law_value(L, t0) + 4 * gb_law_value(L, t0 + h / 2) + gb_law_value(L, t0 + h));
    }
    assert_close(s, gb_law_integral(L, -1.0, 6.0), 1e-6, 1e-12);
    gb_law_destroy(L);
    gb_test_rmtree(dir);
    free(dir);
}

static void expect_law_error(gb_law_kind kind, const char *spec, int code, const char *part)
{
    gb_error_clear();
    gb_law *L = gb_law_create(kind, spec);
    if (L != NULL)
        fail_msg("'%s' was accepted", spec);
    if (gb_error_code() != code || strstr(gb_error_message(), part) == NULL)
        fail_msg("'%s': code %d message '%s' (wanted %d with '%s')", spec, gb_error_code(),
                 gb_error_message(), code, part);
    assert_int_equal(gb_law_check_spec(kind, spec), strncmp(spec, "ramp:", 5) == 0 ? code : GB_OK);
}

static void malformed_laws_refused(void **state)
{
    (void)state;
    expect_law_error(GB_LAW_SPEED, "ramp:600:3000", GB_EINVAL, "is not ramp:RPM0:RPM1:SECONDS");
    expect_law_error(GB_LAW_SPEED, "ramp:600:3000:1:2", GB_EINVAL, "is not ramp:RPM0:RPM1:SECONDS");
    expect_law_error(GB_LAW_SPEED, "ramp:a:3000:1", GB_EINVAL, "is not ramp:");
    expect_law_error(GB_LAW_SPEED, "ramp:600::1", GB_EINVAL, "is not ramp:");
    expect_law_error(GB_LAW_TORQUE, "ramp:1:2", GB_EINVAL, "is not ramp:NM0:NM1:SECONDS");
    expect_law_error(GB_LAW_SPEED, "ramp:600:3000:0", GB_EINVAL, "duration 0 s must be > 0");
    expect_law_error(GB_LAW_SPEED, "ramp:0:3000:1", GB_ECONFIG, "RPM0: speed 0 rpm is outside (0, 30000]");
    expect_law_error(GB_LAW_SPEED, "ramp:600:-5:1", GB_ECONFIG, "RPM1: speed -5 rpm is outside");
    expect_law_error(GB_LAW_SPEED, "ramp:600:40000:1", GB_ECONFIG, "40000 rpm is outside");
    expect_law_error(GB_LAW_TORQUE, "ramp:1:2e6:1", GB_ECONFIG, "torque 2e+06 N m is outside");
    expect_law_error(GB_LAW_SPEED, "/no/such/profile.csv", GB_ENOINPUT, "cannot open '/no/such/profile.csv'");
    char *dir = gb_test_tmpdir();
    const char *p = gb_test_path(dir, "p.csv");
    write_file(p, "time_s,rpm\n0,1000\n1,2000\n1,2500\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, ":4: time 1 s is not after the previous 1 s");
    write_file(p, "0,1000\n2,2000\n1,2500\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, ":3: time 1 s is not after the previous 2 s");
    write_file(p, "0,1000\n1,x\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, ":2: not 'time_s,rpm'");
    write_file(p, "0,1000\n1,2000,3\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, ":2: not 'time_s,rpm'");
    write_file(p, "0,1000\n1,0\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, ":2: speed 0 rpm is outside");
    write_file(p, "time_s,rpm\n0,1000\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, "1 point: a law needs at least 2");
    write_file(p, "");
    expect_law_error(GB_LAW_TORQUE, p, GB_EDATA, "0 points");
    /* slopes stay finite: points a nanosecond apart at least, times within 1e9 s */
    write_file(p, "0,1000\n1e-12,3000\n");
    expect_law_error(GB_LAW_SPEED, p, GB_EDATA, "is within 1 ns of the previous");
    write_file(p, "0,1\n1e12,3\n");
    expect_law_error(GB_LAW_TORQUE, p, GB_EDATA, "time 1e+12 s is outside [-1e9, 1e9] s");
    gb_test_rmtree(dir);
    free(dir);
    const double t[3] = {0, 1, 1}, v[3] = {1, 2, 3};
    assert_null(gb_law_from_points(GB_LAW_TORQUE, t, v, 3));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "point 3: time 1 s is not after"));
    assert_null(gb_law_create(GB_LAW_SPEED, ""));
    assert_int_equal(gb_error_code(), GB_EINVAL);
}

static void parameter_keys(void **state)
{
    (void)state;
    gb_params p = shipped;
    char buf[GB_PATH_MAX];
    assert_int_equal(gb_params_format(&p, "operation.speed_profile", buf, sizeof buf), GB_OK);
    assert_string_equal(buf, "");
    assert_int_equal(gb_params_set(&p, "operation.speed_profile = ramp:600:3000:10"), GB_OK);
    assert_int_equal(gb_params_format(&p, "operation.speed_profile", buf, sizeof buf), GB_OK);
    assert_string_equal(buf, "ramp:600:3000:10");
    assert_int_equal(gb_params_validate(&p), GB_OK);
    assert_int_equal(gb_params_set(&p, "operation.speed_profile=none"), GB_OK);
    assert_string_equal(p.speed_profile, "");
    assert_int_equal(gb_params_set(&p, "operation.torque_profile=ramp:1:x:2"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "operation.torque_profile: 'ramp:1:x:2' is not"));
    assert_int_equal(gb_params_range("operation.speed_profile", NULL, NULL, NULL), GB_EINVAL);
    /* a speed law has no ripple */
    p.speed_ripple_fraction = 0.01;
    p.speed_ripple_Hz = 10;
    strcpy(p.speed_profile, "ramp:600:3000:10");
    assert_int_equal(gb_params_validate(&p), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "speed_ripple_pct and speed_profile are both set"));
    /* in a parameter file, a relative profile is the file's folder's (like the surface);
     * a ramp stays as written */
    char *dir = gb_test_tmpdir();
    write_file(gb_test_path(dir, "prof.csv"), "0,1000\n1,2000\n");
    write_file(gb_test_path(dir, "m.ini"), "[operation]\nspeed_profile = prof.csv\n"
                                          "torque_profile = RAMP:1:2:3\n");
    gb_params q = shipped;
    assert_int_equal(gb_params_load(&q, gb_test_path(dir, "m.ini")), GB_OK);
    assert_string_equal(q.speed_profile, gb_test_path(dir, "prof.csv"));
    assert_string_equal(q.torque_profile, "RAMP:1:2:3");
    gb_model *mq = gb_model_create(&q);
    assert_non_null(mq);
    assert_close(gb_law_value(gb_model_speed_law(mq), 0.5), 1500.0, 1e-12, 0);
    gb_model_destroy(mq);
    gb_test_rmtree(dir);
    free(dir);
    /* a file that is not there: refused when the model reads it (66) */
    p = shipped;
    strcpy(p.speed_profile, "/no/such/law.csv");
    assert_int_equal(gb_params_validate(&p), GB_OK);
    assert_null(gb_model_create(&p));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    assert_non_null(strstr(gb_error_message(), "operation.speed_profile: cannot open"));
}

static void model_under_laws(void **state)
{
    (void)state;
    gb_params p = shipped;
    p.settle_s = 0.1;
    strcpy(p.speed_profile, "ramp:900:2700:3");
    strcpy(p.torque_profile, "ramp:4:12:3");
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    /* the model's operating point is the laws' start */
    assert_close(gb_model_params(m)->worm_speed_rad_s, 900 * 2 * M_PI / 60, 0, 1e-15);
    assert_close(gb_model_params(m)->gear_torque_Nm, 4.0, 0, 0);
    assert_non_null(gb_model_speed_law(m));
    assert_non_null(gb_model_torque_law(m));
    /* the statics at the law's first torque: those of the constant 4 N m */
    gb_params c = shipped;
    c.gear_torque_Nm = 4.0;
    double qa[GB_NDOF], qb[GB_NDOF], fa, fb, ta, tb;
    assert_int_equal(gb_model_statics(m, qa, &fa, &ta), GB_OK);
    assert_int_equal(gb_statics(&c, qb, &fb, &tb), GB_OK);
    for (int i = 0; i < GB_NDOF; i++)
        assert_true(qa[i] == qb[i]);
    assert_true(fa == fb && ta == tb);
    /* the motor angle: 900 rpm through the settling, then the ramp's closed form */
    const double w0 = 900 * 2 * M_PI / 60, acc = 600 * 2 * M_PI / 60;   /* rad/s per s */
    for (double t = 0.0; t < 4.0; t += 0.0531) {
        double tl = t - 0.1, want, ws, wa, sp, ac;
        if (tl <= 0) {
            want = w0 * t; ws = w0; wa = 0;
        } else if (tl < 3) {
            want = w0 * 0.1 + w0 * tl + 0.5 * acc * tl * tl; ws = w0 + acc * tl; wa = acc;
        } else {
            want = w0 * 0.1 + w0 * 3 + 4.5 * acc + 3 * w0 * (tl - 3); ws = 3 * w0; wa = 0;
        }
        assert_close(gb_model_motor_angle(m, t, &sp, &ac), want, 1e-9, 1e-13);
        assert_close(sp, ws, 1e-9, 1e-13);
        assert_close(ac, wa, 1e-9, 1e-13);
    }
    /* the state report: total angles are the law's motion plus u; the load is the law's */
    double y[GB_NSTATE] = {0};
    memcpy(y, qa, sizeof qa);
    gb_model_state s;
    const double t = 1.6;
    assert_int_equal(gb_model_evaluate(m, t, y, &s), GB_OK);
    double phi = gb_model_motor_angle(m, t, NULL, NULL), om_w, om_g;
    gb_model_nominal_speeds(m, &om_w, &om_g);
    assert_close(s.q[3], y[3] + phi, 1e-12, 1e-15);   /* C_R = +1 */
    assert_close(s.q[7], y[7] + om_g / om_w * phi, 1e-12, 1e-14);
    assert_close(s.external[7], 4.0 + 8.0 * 1.5 / 3.0, 1e-12, 0);   /* C_H C_R = +1 */
    /* df/dt of the Jacobian: the pitch at the law's speed and the load's slope (constant
     * stiffness: the only explicit time dependence is the laws') */
    gb_model_destroy(m);
    p.mesh_constant_N_per_m = 2e8;
    m = gb_model_create(&p);
    assert_non_null(m);
    y[GB_NDOF + 3] = 0.3;
    double J[GB_NSTATE * GB_NSTATE], dfdt[GB_NSTATE], fp[GB_NSTATE], fm[GB_NSTATE];
    const double h = 1e-6;
    assert_int_equal(gb_model_jacobian(t, y, J, dfdt, m), GB_OK);
    gb_model_rhs(t + h, y, fp, m);
    gb_model_rhs(t - h, y, fm, m);
    for (int i = 0; i < GB_NSTATE; i++)   /* linear laws: the central difference is exact */
        assert_close(dfdt[i], (fp[i] - fm[i]) / (2 * h), 1e-7, 1e-6);
    assert_close(dfdt[GB_NDOF + 7], 8.0 / 3.0 / p.gear_inertia_kgm2, 0, 1e-6);
    gb_model_destroy(m);
}

static void campbell_constant_torque(void **state)
{
    (void)state;
    gb_params p = shipped;
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    gb_mode md[GB_NDOF];
    size_t n;
    assert_int_equal(gb_model_modes(m, md, &n), GB_OK);
    const double orders[2] = {2.5, 40.0};
    gb_campbell_options o = {.rpm_min = 600, .rpm_max = 30000, .n_speeds = 51, .orders = orders,
                             .n_orders = 2, .harmonics = 3};
    gb_campbell *c = NULL;
    assert_int_equal(gb_campbell_compute(m, &o, &c), GB_OK);
    assert_int_equal(c->n_speeds, 51);
    assert_int_equal(c->n_lines, 5);
    assert_true(c->rpm[0] == 600 && c->rpm[50] == 30000);
    assert_int_equal(c->torque_varies, 0);
    const double k[5] = {1, 2, 3, 2.5, 40};
    size_t want = 0;
    for (size_t l = 0; l < 5; l++) {
        assert_true(c->lines[l].order == k[l]);
        assert_int_equal(c->lines[l].harmonic, l < 3 ? (int)l + 1 : 0);
        for (size_t j = 0; j < GB_NDOF; j++) {
            double r = 60 * md[j].frequency_hz / k[l];
            if (r < 600 || r > 30000)
                continue;
            want++;
            /* the closed form k rpm / 60 = f, listed */
            int found = 0;
            for (size_t x = 0; x < c->n_crossings; x++)
                if (c->crossings[x].line == l && c->crossings[x].mode == j) {
                    assert_close(c->crossings[x].rpm, r, 0, 1e-14);
                    assert_close(c->crossings[x].frequency_hz, md[j].frequency_hz, 0, 1e-14);
                    assert_string_equal(c->crossings[x].dof, md[j].dof);
                    found = 1;
                }
            assert_true(found);
        }
    }
    assert_int_equal(c->n_crossings, want);
    assert_true(want >= 8);
    for (size_t x = 1; x < c->n_crossings; x++)
        assert_true(c->crossings[x].rpm >= c->crossings[x - 1].rpm);
    for (size_t i = 0; i < c->n_speeds; i++)   /* one operating point: the same modes */
        for (size_t j = 0; j < GB_NDOF; j++)
            assert_true(c->frequency_hz[i * GB_NDOF + j] == md[j].frequency_hz);
    gb_campbell_destroy(c);
    gb_campbell_destroy(NULL);

    /* options refused, naming what is wrong */
    struct { gb_campbell_options o; const char *msg; } bad[] = {
        {{.rpm_min = 0, .rpm_max = 3000, .harmonics = 1}, "need 0 < rpm_min < rpm_max"},
        {{.rpm_min = 3000, .rpm_max = 600, .harmonics = 1}, "need 0 < rpm_min < rpm_max"},
        {{.rpm_min = 600, .rpm_max = 40000, .harmonics = 1}, "<= 30000"},
        {{.rpm_min = 600, .rpm_max = 3000, .n_speeds = 1, .harmonics = 1}, "1 speeds"},
        {{.rpm_min = 600, .rpm_max = 3000, .harmonics = 0}, "no order lines"},
        {{.rpm_min = 600, .rpm_max = 3000, .harmonics = 65}, "harmonics 65"},
        {{.rpm_min = 600, .rpm_max = 3000, .orders = (const double[]){-1}, .n_orders = 1}, "order -1"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        c = (gb_campbell *)1;
        assert_int_equal(gb_campbell_compute(m, &bad[i].o, &c), GB_EINVAL);
        assert_null(c);
        if (strstr(gb_error_message(), bad[i].msg) == NULL)
            fail_msg("case %zu: '%s' lacks '%s'", i, gb_error_message(), bad[i].msg);
    }
    gb_model_destroy(m);
    /* a torque law without a speed law: no torque per speed */
    strcpy(p.torque_profile, "ramp:2:12:10");
    m = gb_model_create(&p);
    assert_non_null(m);
    o = (gb_campbell_options){.rpm_min = 600, .rpm_max = 3000, .harmonics = 1};
    assert_int_equal(gb_campbell_compute(m, &o, &c), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "a torque law without a speed law"));
    gb_model_destroy(m);
}

/* With a speed and a torque law the modes move with the torque: each crossing must
 * satisfy k rpm / 60 = f_mode at the torque the run-up has at that speed, with the
 * modes computed here independently (gb_modes on a parameter copy at that torque). */
static void campbell_torque_law(void **state)
{
    (void)state;
    gb_params p = shipped;
    p.beta_s = 1e-5;
    strcpy(p.speed_profile, "ramp:600:3000:10");
    strcpy(p.torque_profile, "ramp:0.5:12:10");
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    const double orders[1] = {40.0};
    gb_campbell_options o = {.rpm_min = 600, .rpm_max = 3000, .n_speeds = 41, .orders = orders,
                             .n_orders = 1, .harmonics = 1};
    gb_campbell *c = NULL;
    assert_int_equal(gb_campbell_compute(m, &o, &c), GB_OK);
    assert_int_equal(c->torque_varies, 1);
    /* the torque at a speed: the ramps are simultaneous, so T = 0.5 + 11.5 (rpm - 600) / 2400 */
    for (size_t i = 0; i < c->n_speeds; i++)
        assert_close(c->torque_Nm[i], 0.5 + 11.5 * (c->rpm[i] - 600) / 2400, 1e-12, 1e-12);
    /* the lowest mode moves with the torque (the surface stiffens under load) */
    assert_true(c->frequency_hz[(c->n_speeds - 1) * GB_NDOF] > c->frequency_hz[0] + 5.0);
    assert_true(c->n_crossings >= 1);
    gb_params q = shipped;
    q.beta_s = 1e-5;
    for (size_t x = 0; x < c->n_crossings; x++) {
        const gb_campbell_crossing *cr = &c->crossings[x];
        q.gear_torque_Nm = 0.5 + 11.5 * (cr->rpm - 600) / 2400;
        assert_close(cr->torque_Nm, q.gear_torque_Nm, 1e-9, 1e-9);
        gb_mode md[GB_NDOF];
        size_t n;
        assert_int_equal(gb_modes(&q, md, &n), GB_OK);
        /* bisected to 1e-9 of the speed: the line and the mode agree to that */
        double k = c->lines[cr->line].order;
        assert_close(k * cr->rpm / 60, md[cr->mode].frequency_hz, 0, 1e-8);
        assert_string_equal(cr->dof, md[cr->mode].dof);
    }
    gb_campbell_destroy(c);
    gb_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ramp_closed_form),
        cmocka_unit_test(profile_file_read_and_interpolated),
        cmocka_unit_test(malformed_laws_refused),
        cmocka_unit_test(parameter_keys),
        cmocka_unit_test(model_under_laws),
        cmocka_unit_test(campbell_constant_torque),
        cmocka_unit_test(campbell_torque_law),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
