/* The force contributions (paper Table 8, Figs. 24-27; src/validate/contributions.c)
 * against known answers: mu = 0 gives exactly no friction; friction has no z component
 * in any hand/rotation case (s has no z); the mean friction in x is mu N cos(lambda)
 * and, from the gear's torque balance, mu cos(lambda) T_g / (R_g (C2 - mu sin lambda));
 * the means add up to minus the bearing forces and equal the statics; the efficiency is
 * the classical worm efficiency; the harmonics equal an independent DFT of the time
 * series (exactly constant speed: a synthetic recording with known orders; and the
 * model at 1500 rpm, 1024 samples per revolution); the JSON shape of README.md exactly;
 * failure paths with exact codes. Simulations are short (0.3 s after 0.1 s settling). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/insights.h"
#include "gearbench/model.h"
#include "gearbench/results.h"
#include "gearbench/bench.h"
#include "gearbench/tach.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void shipped(gb_params *p, double duration)
{
    gb_params_init(p);
    char path[4096];
    snprintf(path, sizeof path, "%s/datasets/worm-gear.ini", gb_test_source_dir());
    assert_int_equal(gb_params_load(p, path), GB_OK);
    p->duration_s = duration;
}

static double lead_angle(const gb_params *p)
{
    return atan(p->worm_starts * p->gear_radius_m / (p->gear_teeth * p->worm_radius_m));
}

/* ---- names ------------------------------------------------------------------------- */

static void test_names(void **state)
{
    (void)state;
    char buf[48];
    assert_int_equal(gb_contrib_channel_name(GB_BODY_WORM, GB_DIR_X, GB_CONTRIB_FRICTION, buf,
                                             sizeof buf), GB_OK);
    assert_string_equal(buf, "friction_worm_x");
    assert_int_equal(gb_contrib_channel_name(GB_BODY_GEAR, GB_DIR_Z, GB_CONTRIB_VISCOUS, buf,
                                             sizeof buf), GB_OK);
    assert_string_equal(buf, "viscous_gear_z");
    assert_int_equal(gb_contrib_channel_name(2, 0, 0, buf, sizeof buf), GB_EINVAL);
    assert_int_equal(gb_contrib_channel_name(0, 3, 0, buf, sizeof buf), GB_EINVAL);
    assert_int_equal(gb_contrib_channel_name(0, 0, -1, buf, sizeof buf), GB_EINVAL);
    assert_int_equal(gb_contrib_channel_name(0, 0, 0, buf, 8), GB_EINVAL);
    assert_int_equal(gb_contrib_bearing_name(GB_BODY_GEAR, GB_DIR_Y, buf, sizeof buf), GB_OK);
    assert_string_equal(buf, "bearing_gear_y");
    assert_int_equal(gb_contrib_bearing_name(GB_BODY_WORM, 3, buf, sizeof buf), GB_EINVAL);
    assert_string_equal(gb_error_message(), "no bearing (body 0, direction 3)");
    assert_int_equal(gb_contrib_bearing_name(GB_BODY_WORM, GB_DIR_X, buf, 14), GB_EINVAL);
    assert_string_equal(gb_contrib_kind_name(GB_CONTRIB_MESH), "mesh");
    assert_string_equal(gb_contrib_body_name(GB_BODY_GEAR), "gear");
    assert_string_equal(gb_contrib_dir_name(GB_DIR_Y), "y");
    assert_null(gb_contrib_kind_name(3));
    assert_null(gb_contrib_body_name(-1));
    assert_null(gb_contrib_dir_name(3));
}

/* ---- friction ---------------------------------------------------------------------- */

static void test_mu_zero_no_friction(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p, 0.3);
    p.mu = 0.0;
    gb_contributions c;
    gb_recording *rec = NULL;
    assert_int_equal(gb_contributions_compute(&p, NULL, &c, &rec, NULL, NULL), GB_OK);
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            const gb_contrib_value *v = &c.value[b][d][GB_CONTRIB_FRICTION];
            assert_true(v->mean == 0.0 && v->harmonics == 0.0);
            char name[48];
            gb_contrib_channel_name(b, d, GB_CONTRIB_FRICTION, name, sizeof name);
            gb_channel ch;
            assert_int_equal(gb_recording_get(rec, name, &ch), GB_OK);
            for (size_t i = 0; i < ch.length; i++)
                assert_true(ch.data[i] == 0.0);
        }
    /* without friction the only loss is damping of the vibration: efficiency ~ 1 */
    assert_close(c.efficiency, 1.0, 1e-4, 0);
    gb_recording_destroy(rec);
}

/* In all four hand/rotation cases: no z friction (exactly), x friction = mu C_R cos(lambda)
 * times the mean normal force, the gear's torque balance gives that force in closed
 * form, and the power ratio is the classical worm efficiency. */
static void test_friction_all_configurations(void **state)
{
    (void)state;
    static const int hands[4] = {1, 1, -1, -1}, rots[4] = {1, -1, 1, -1};
    for (int cfg = 0; cfg < 4; cfg++) {
        gb_params p;
        shipped(&p, 0.3);
        p.hand = hands[cfg];
        p.rotation = rots[cfg];
        gb_contributions c;
        gb_recording *rec = NULL;
        assert_int_equal(gb_contributions_compute(&p, NULL, &c, &rec, NULL, NULL), GB_OK);
        for (int b = 0; b < GB_CONTRIB_BODIES; b++) {
            const gb_contrib_value *z = &c.value[b][GB_DIR_Z][GB_CONTRIB_FRICTION];
            assert_true(z->mean == 0.0 && z->harmonics == 0.0);
        }
        /* the mean normal force through the same chain (mesh_force = N for 'total') */
        const char *ch[1] = {"mesh_force"};
        gb_chain_options co;
        gb_chain_options_init(&co);
        co.tach = "tach_worm";
        co.channels = ch;
        co.n_channels = 1;
        gb_chain_result *res = gb_chain_run(rec, &co);
        assert_non_null(res);
        double n_mean = res->channels[0].orders[0];
        gb_chain_result_destroy(res);
        double lam = lead_angle(&p), phi = p.pressure_angle_rad;
        double fx = c.value[GB_BODY_WORM][GB_DIR_X][GB_CONTRIB_FRICTION].mean;
        /* linear chain: the identity holds to rounding */
        assert_close(fx, p.mu * p.rotation * cos(lam) * n_mean, 0, 1e-9);
        assert_close(c.value[GB_BODY_GEAR][GB_DIR_X][GB_CONTRIB_FRICTION].mean, -fx, 0, 1e-12);
        /* torque balance of the gear on average: T_g = N R_g (C2 - mu sin lambda); the
         * only error is the mean of J qddot over a finite window (tiny) */
        double c2 = cos(phi) * cos(lam);
        double n_closed = p.gear_torque_Nm / (p.gear_radius_m * (c2 - p.mu * sin(lam)));
        assert_close(n_mean, n_closed, 0, 1e-5);
        double eta = (cos(phi) - p.mu * tan(lam)) / (cos(phi) + p.mu / tan(lam));
        assert_close(c.efficiency, eta, 0, 1e-4); /* 0.6358 for mu = 0.05 */
        assert_close(c.mean_rpm, 1200.0, 0, 1e-6);
        gb_recording_destroy(rec);
    }
}

/* mu N s_x grows linearly at small mu, with the slope cos(lambda) T_g / (R_g C2) and
 * the curvature of 1 / (C2 - mu sin lambda). */
static void test_friction_linear_in_mu(void **state)
{
    (void)state;
    double mus[3] = {0.005, 0.01, 0.02}, fx[3];
    gb_params p;
    for (int i = 0; i < 3; i++) {
        shipped(&p, 0.3);
        p.mu = mus[i];
        gb_contributions c;
        assert_int_equal(gb_contributions_compute(&p, NULL, &c, NULL, NULL, NULL), GB_OK);
        fx[i] = c.value[GB_BODY_WORM][GB_DIR_X][GB_CONTRIB_FRICTION].mean;
    }
    double lam = lead_angle(&p), c2 = cos(p.pressure_angle_rad) * cos(lam);
    for (int i = 0; i < 3; i++) {
        double closed = mus[i] * cos(lam) * p.gear_torque_Nm /
                        (p.gear_radius_m * (c2 - mus[i] * sin(lam)));
        assert_close(fx[i], closed, 0, 1e-5);
    }
    /* doubling mu doubles the force to within the curvature mu sin(lambda) / C2 ~ 1e-3 */
    assert_close(fx[2] / fx[1], 2.0, 0, 2.5e-3);
    assert_close(fx[1] / fx[0], 2.0, 0, 1.2e-3);
}

/* ---- means ------------------------------------------------------------------------- */

static void test_means_add_up_to_bearing_and_statics(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p, 0.3);
    gb_contributions c;
    assert_int_equal(gb_contributions_compute(&p, NULL, &c, NULL, NULL, NULL), GB_OK);
    gb_model *m = gb_model_create(&p);
    assert_non_null(m);
    double u[GB_NDOF];
    assert_int_equal(gb_model_statics(m, u, NULL, NULL), GB_OK);
    gb_model_destroy(m);
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            const gb_contrib_value *v = c.value[b][d];
            double sum = v[GB_CONTRIB_MESH].mean + v[GB_CONTRIB_VISCOUS].mean +
                         v[GB_CONTRIB_FRICTION].mean;
            double bear = c.bearing_mean[b][d];
            /* M qddot averages to (M/T)(w_end - w_start) over the analysed window T:
             * w ~ 2 pi f u with a ripple u ~ 1.3 N / k_b ~ 1e-8 m at 25-75 Hz gives
             * |w| < 5e-6 m/s, so 0.8 kg x 1e-5 m/s / 0.25 s ~ 3e-5 N at most */
            assert_close(sum, -bear, 5e-5, 1e-9);
            /* the viscous force is a velocity: its mean is the correlation of the
             * stiffness ripple with d delta/dt, far below the mesh force */
            assert_true(fabs(v[GB_CONTRIB_VISCOUS].mean) < 1e-3 * fabs(v[GB_CONTRIB_MESH].mean));
            /* statics: bearing = k_b u at the mean operating point */
            assert_close(bear, p.bearing_N_per_m * u[4 * b + d], 1e-3, 1e-4);
        }
    /* Newton's third law at the mesh: worm and gear contributions are opposite */
    for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
        assert_close(c.value[0][d][GB_CONTRIB_MESH].mean, -c.value[1][d][GB_CONTRIB_MESH].mean,
                     0, 1e-12);
        assert_close(c.value[0][d][GB_CONTRIB_MESH].harmonics,
                     c.value[1][d][GB_CONTRIB_MESH].harmonics, 0, 1e-12);
    }
}

/* ---- harmonics ----------------------------------------------------------------------- */

/* Amplitude of x at `cycles` cycles over n samples (a direct DFT bin: independent of
 * FFTW and of the chain). */
static double dft_amplitude(const double *x, size_t n, double cycles)
{
    double re = 0.0, im = 0.0;
    for (size_t i = 0; i < n; i++) {
        double a = 2.0 * M_PI * cycles * (double)i / (double)n;
        re += x[i] * cos(a);
        im -= x[i] * sin(a);
    }
    return 2.0 * hypot(re, im) / (double)n;
}

/* A recording at exactly constant speed (the tach synthesised from theta = Omega t) with
 * every channel the analysis reads set to known orders of the worm revolution plus a
 * non-synchronous tone that the TSA must average out. */
static void test_harmonics_synthetic_constant_speed(void **state)
{
    (void)state;
    const double fs = 25600.0, rev_hz = 25.0; /* 1500 rpm: 1024 samples per revolution */
    const size_t n = 25600;                   /* 1 s, 25 revolutions */
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    double *theta = malloc((n + 64) * sizeof *theta), *x = malloc(n * sizeof *x);
    assert_non_null(theta);
    assert_non_null(x);
    for (size_t i = 0; i < n + 64; i++)
        theta[i] = 2.0 * M_PI * rev_hz * (double)i / fs;
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    assert_int_equal(gb_pulse_synthesize(theta, n + 64, fs, x, n, fs, &so, NULL, NULL), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach_worm", "V", fs, x, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 0, 25), GB_OK);
    assert_int_equal(gb_recording_set_meta_number(rec, "worm_starts", 1), GB_OK);

    static const char *const extra[] = {"bearing_worm_x", "bearing_worm_y", "bearing_worm_z",
                                        "bearing_gear_x", "bearing_gear_y", "bearing_gear_z",
                                        "te", "power_in", "power_out"};
    char names[27][48];
    size_t nn = 0;
    for (int b = 0; b < 2; b++)
        for (int d = 0; d < 3; d++)
            for (int k = 0; k < 3; k++)
                gb_contrib_channel_name(b, d, k, names[nn++], sizeof names[0]);
    for (size_t i = 0; i < 9; i++)
        snprintf(names[nn++], sizeof names[0], "%s", extra[i]);
    /* channel j: mean 10 + j, order h amplitude (j + 1) * 0.1 / h, + a 7.3 Hz tone */
    for (size_t j = 0; j < nn; j++) {
        for (size_t i = 0; i < n; i++) {
            double th = 2.0 * M_PI * rev_hz * (double)i / fs, t = (double)i / fs;
            x[i] = 10.0 + (double)j;
            for (int h = 1; h <= 3; h++)
                x[i] += (double)(j + 1) * 0.1 / h * cos(h * th + 0.3 * h + 0.1 * (double)j);
            x[i] += 0.05 * sin(2.0 * M_PI * 7.3 * t);
        }
        assert_int_equal(gb_recording_add(rec, names[j], "N", fs, x, n), GB_OK);
    }
    gb_contributions c;
    assert_int_equal(gb_contributions_analyse(rec, NULL, &c), GB_OK);
    assert_int_equal(c.mesh_order, 1);
    assert_int_equal(c.samples_per_rev, 1024);
    assert_close(c.mean_rpm, 1500.0, 0, 1e-9);
    /* the 7.3 Hz tone averages to sin(pi R f/f_rev) / (R sin(pi f/f_rev)) of itself,
     * at most 0.05 / (R sin(pi 7.3/25)) ~ 2.5e-3 / R over R revolutions */
    double leak = 0.05 / ((double)c.revolutions * sin(M_PI * 7.3 / 25.0));
    for (int b = 0; b < 2; b++)
        for (int d = 0; d < 3; d++)
            for (int k = 0; k < 3; k++) {
                size_t j = ((size_t)b * 3 + (size_t)d) * 3 + (size_t)k;
                const gb_contrib_value *v = &c.value[b][d][k];
                assert_close(v->mean, 10.0 + (double)j, leak, 1e-6);
                double sum = 0.0;
                for (int h = 1; h <= 3; h++) {
                    double a = (double)(j + 1) * 0.1 / h;
                    /* the resampler's documented accuracy, 1e-4, plus the tone's leak */
                    assert_close(v->harmonic[h - 1], a, leak, 1e-4);
                    sum += a;
                }
                assert_close(v->harmonics, sum, 3 * leak, 1e-4);
                /* and an independent DFT of the time series over 24 whole revolutions */
                gb_channel ch;
                assert_int_equal(gb_recording_get(rec, names[j], &ch), GB_OK);
                for (int h = 1; h <= 3; h++)
                    assert_close(v->harmonic[h - 1], dft_amplitude(ch.data, 24 * 1024, 24.0 * h),
                                 2 * leak, 1e-4);
            }
    assert_close(c.te_index, 0.1 * 25, leak, 1e-4);
    assert_close(c.efficiency, (10.0 + 26) / (10.0 + 25), 2 * leak / 35.0, 1e-9);
    free(theta);
    free(x);
    gb_recording_destroy(rec);
}

/* The model itself at 1500 rpm (1024 samples per worm revolution at 25.6 kHz): the
 * worm speed is constant up to the vibration u_w ~ delta / R_w ~ 1e-5 rad, so the
 * chain's harmonics must equal a DFT of the raw time series at h * 25 Hz within the
 * resampler's 1e-4. Friction on the elastic normal force (the paper's printed model),
 * so that the friction harmonics are mu times the elastic ripple: with the default
 * 'total' force the elastic and viscous ripples cancel (docs/model.md) down to ~1e-4 N on
 * 190 N, the integrator's tolerance, which is noise to any estimator. */
static void test_harmonics_model_vs_dft(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p, 0.3);
    p.worm_speed_rad_s = 1500.0 * 2.0 * M_PI / 60.0;
    p.normal_force = GB_NORMAL_ELASTIC;
    gb_contributions c;
    gb_recording *rec = NULL;
    assert_int_equal(gb_contributions_compute(&p, NULL, &c, &rec, NULL, NULL), GB_OK);
    assert_true(c.revolutions >= 5);
    const size_t revs = 6; /* 0.3 s = 7.5 revolutions */
    int checked = 0;
    for (int b = 0; b < 2; b++)
        for (int d = 0; d < 3; d++)
            for (int k = 0; k < 3; k++) {
                char name[48];
                gb_contrib_channel_name(b, d, k, name, sizeof name);
                gb_channel ch;
                assert_int_equal(gb_recording_get(rec, name, &ch), GB_OK);
                assert_true(ch.length >= revs * 1024);
                const gb_contrib_value *v = &c.value[b][d][k];
                for (int h = 1; h <= 3; h++) {
                    double ref = dft_amplitude(ch.data, revs * 1024, (double)(revs * h));
                    assert_close(v->harmonic[h - 1], ref, 1e-12, 1e-4);
                    checked += ref > 1e-4;
                }
            }
    assert_true(checked >= 30); /* all but z friction: 16 channels x 3 harmonics - noise */
    assert_true(c.value[GB_BODY_WORM][GB_DIR_X][GB_CONTRIB_FRICTION].harmonics > 1e-3);
    gb_recording_destroy(rec);
}

/* ---- JSON, CSV ---------------------------------------------------------------------- */

static void fill_known(gb_contributions *c)
{
    memset(c, 0, sizeof *c);
    for (int b = 0; b < 2; b++)
        for (int d = 0; d < 3; d++)
            for (int k = 0; k < 3; k++) {
                gb_contrib_value *v = &c->value[b][d][k];
                v->mean = 100.0 * b + 10.0 * d + k + 0.5;
                v->harmonic[0] = 0.25 * (b + 1);
                v->harmonic[1] = 0.125 * (d + 1);
                v->harmonic[2] = 0.0625 * (k + 1);
                v->harmonics = v->harmonic[0] + v->harmonic[1] + v->harmonic[2];
            }
}

static void test_json_shape(void **state)
{
    (void)state;
    gb_contributions c;
    fill_known(&c);
    json_t *doc = gb_contributions_json(&c);
    assert_non_null(doc);
    /* exactly {"gear": .., "worm": ..} in that order, each exactly x, y, z, each exactly
     * mesh, viscous, friction, each exactly mean and harmonics */
    static const char *const bodies[2] = {"gear", "worm"};
    static const int body_index[2] = {GB_BODY_GEAR, GB_BODY_WORM};
    static const char *const dirs[3] = {"x", "y", "z"}, *const kinds[3] = {"mesh", "viscous",
                                                                             "friction"};
    assert_int_equal(json_object_size(doc), 2);
    void *it = json_object_iter(doc);
    for (int bi = 0; bi < 2; bi++, it = json_object_iter_next(doc, it)) {
        assert_non_null(it);
        assert_string_equal(json_object_iter_key(it), bodies[bi]);
        json_t *body = json_object_iter_value(it);
        assert_int_equal(json_object_size(body), 3);
        void *jt = json_object_iter(body);
        for (int d = 0; d < 3; d++, jt = json_object_iter_next(body, jt)) {
            assert_string_equal(json_object_iter_key(jt), dirs[d]);
            json_t *dir = json_object_iter_value(jt);
            assert_int_equal(json_object_size(dir), 3);
            void *kt = json_object_iter(dir);
            for (int k = 0; k < 3; k++, kt = json_object_iter_next(dir, kt)) {
                assert_string_equal(json_object_iter_key(kt), kinds[k]);
                json_t *v = json_object_iter_value(kt);
                assert_int_equal(json_object_size(v), 2);
                void *vt = json_object_iter(v);
                assert_string_equal(json_object_iter_key(vt), "mean");
                vt = json_object_iter_next(v, vt);
                assert_string_equal(json_object_iter_key(vt), "harmonics");
                const gb_contrib_value *e = &c.value[body_index[bi]][d][k];
                assert_true(json_real_value(json_object_get(v, "mean")) == e->mean);
                assert_true(json_real_value(json_object_get(v, "harmonics")) == e->harmonics);
            }
        }
    }
    assert_null(it);
    json_decref(doc);
    /* a non-finite value is null, like every writer of results */
    c.value[0][0][0].mean = NAN;
    doc = gb_contributions_json(&c);
    assert_true(json_is_null(json_object_get(json_object_get(json_object_get(
        json_object_get(doc, "worm"), "x"), "mesh"), "mean")));
    json_decref(doc);
}

static void test_write_files(void **state)
{
    (void)state;
    gb_contributions c;
    fill_known(&c);
    char *dir = gb_test_tmpdir();
    assert_non_null(dir);
    const char *csv = gb_test_path(dir, "c.csv"), *js = gb_test_path(dir, "c.json");
    assert_int_equal(gb_contributions_write(&c, csv), GB_OK);
    assert_int_equal(gb_contributions_write(&c, js), GB_OK);
    FILE *f = fopen(csv, "r");
    assert_non_null(f);
    char line[512];
    assert_non_null(fgets(line, sizeof line, f));
    assert_string_equal(line, "body,direction,contribution,mean_N,harmonics_N,h1_N,h2_N,h3_N\n");
    int rows = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        char body[8], dir_[4], kind[16];
        double mean, harm, h1, h2, h3;
        assert_int_equal(sscanf(line, "%7[^,],%3[^,],%15[^,],%lf,%lf,%lf,%lf,%lf", body, dir_,
                                kind, &mean, &harm, &h1, &h2, &h3), 8);
        int b = rows / 9, d = rows / 3 % 3, k = rows % 3;
        assert_string_equal(body, gb_contrib_body_name(b));
        assert_string_equal(dir_, gb_contrib_dir_name(d));
        assert_string_equal(kind, gb_contrib_kind_name(k));
        assert_true(mean == c.value[b][d][k].mean && harm == c.value[b][d][k].harmonics);
        assert_true(h3 == c.value[b][d][k].harmonic[2]);
        rows++;
    }
    fclose(f);
    assert_int_equal(rows, 18);
    json_error_t err;
    json_t *doc = json_load_file(js, 0, &err), *ref = gb_contributions_json(&c);
    assert_non_null(doc);
    assert_true(json_equal(doc, ref));
    json_decref(doc);
    json_decref(ref);
    /* failure paths: another extension, a folder that does not exist; nothing left */
    assert_int_equal(gb_contributions_write(&c, gb_test_path(dir, "c.txt")), GB_EINVAL);
    assert_int_equal(gb_contributions_write(&c, gb_test_path(dir, "no/such/c.json")),
                     GB_ECANTCREAT);
    assert_int_equal(gb_contributions_write(&c, gb_test_path(dir, "no/such/c.csv")),
                     GB_ECANTCREAT);
    assert_int_equal(gb_contributions_write(NULL, csv), GB_EINVAL);
    gb_test_rmtree(dir);
    free(dir);
}

/* ---- failure paths ------------------------------------------------------------------- */

static void test_failures(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p, 0.3);
    gb_recording *rec = NULL;
    gb_contributions c;
    /* the worm at rest: nothing to average over */
    gb_params q = p;
    q.worm_speed_rad_s = 0.0;
    assert_int_equal(gb_contributions_simulate(&q, &rec, NULL, NULL), GB_EDATA);
    assert_null(rec);
    /* invalid parameters */
    q = p;
    q.mu = -0.1;
    assert_int_equal(gb_contributions_compute(&q, NULL, &c, &rec, NULL, NULL), GB_ECONFIG);
    assert_null(rec);
    assert_int_equal(gb_contributions_simulate(NULL, &rec, NULL, NULL), GB_EINVAL);
    assert_int_equal(gb_contributions_simulate(&p, NULL, NULL, NULL), GB_EINVAL);
    /* a recording without the contribution channels */
    gb_recording *sim = NULL;
    q = p;
    q.duration_s = 0.2;
    assert_int_equal(gb_simulate(&q, &sim, NULL, NULL), GB_OK);
    assert_int_equal(gb_contributions_analyse(sim, NULL, &c), GB_ENOTFOUND);
    gb_recording_destroy(sim);
    /* bad analysis options on a good series, then NaN in one contribution */
    assert_int_equal(gb_contributions_simulate(&q, &rec, NULL, NULL), GB_OK);
    gb_contrib_options o;
    gb_contrib_options_init(&o);
    o.samples_per_rev = 1023;
    assert_int_equal(gb_contributions_analyse(rec, &o, &c), GB_EINVAL);
    o.samples_per_rev = 8; /* 3 harmonics of order 2 need S/2 > 6 */
    o.mesh_order = 2;
    assert_int_equal(gb_contributions_analyse(rec, &o, &c), GB_EINVAL);
    gb_channel ch;
    assert_int_equal(gb_recording_get(rec, "viscous_gear_y", &ch), GB_OK);
    ((double *)ch.data)[100] = NAN; /* test-only: poke the stored series */
    assert_int_equal(gb_contributions_analyse(rec, NULL, &c), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "viscous_gear_y"));
    gb_recording_destroy(rec);
    /* no meta worm_starts and no mesh order given */
    gb_recording *bare = gb_recording_create();
    double z[8] = {0};
    assert_int_equal(gb_recording_add(bare, "tach_worm", "V", 1000.0, z, 8), GB_OK);
    assert_int_equal(gb_contributions_analyse(bare, NULL, &c), GB_EINVAL);
    gb_recording_destroy(bare);
    assert_int_equal(gb_contributions_analyse(NULL, NULL, &c), GB_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_mu_zero_no_friction),
        cmocka_unit_test(test_friction_all_configurations),
        cmocka_unit_test(test_friction_linear_in_mu),
        cmocka_unit_test(test_means_add_up_to_bearing_and_statics),
        cmocka_unit_test(test_harmonics_synthetic_constant_speed),
        cmocka_unit_test(test_harmonics_model_vs_dft),
        cmocka_unit_test(test_json_shape),
        cmocka_unit_test(test_write_files),
        cmocka_unit_test(test_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
