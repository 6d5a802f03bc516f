/* The synthetic bench (gearbench/synth.h) against known answers: the PRNG's reference
 * sequence and statistics, the housing path's gain (mass line, resonance, AC coupling),
 * the ADC, the tapes' joint and printing errors and their recovery by gb_tape_estimate
 * from the calibration recording, the motor ripple in the IAS, the 50 Hz line in the
 * spectrum, the calibration restoring the TE through gb_tape_match, determinism (same
 * seed, same bytes; another seed, other noise), the shipped datasets/campaign/
 * regenerated bit for bit, and the campaign writer's failure paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/dsp.h"
#include "gearbench/bench.h"
#include "gearbench/error.h"
#include "gearbench/synth.h"
#include "gearbench/tach.h"
#include "gearbench/validate.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char *tmp;
static gb_params model;   /* the shipped datasets/worm-gear.ini */
static char params_path[GB_PATH_MAX];

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return 1;
    snprintf(params_path, sizeof params_path, "%s/datasets/worm-gear.ini", gb_test_source_dir());
    gb_params_init(&model);
    return gb_params_load(&model, params_path) != GB_OK;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static gb_channel get(const gb_recording *rec, const char *name)
{
    gb_channel c;
    if (gb_recording_get(rec, name, &c) != GB_OK)
        fail_msg("%s", gb_error_message());
    return c;
}

/* amplitude and phase of x at frequency f (least squares on cos/sin over [i0, n)) */
static double complex tone_fit(const double *x, size_t i0, size_t n, double fs, double f)
{
    double cc = 0, ss = 0, cs = 0, xc = 0, xs = 0;
    for (size_t i = i0; i < n; i++) {
        double w = 2 * M_PI * f * (double)i / fs, c = cos(w), s = sin(w);
        cc += c * c;
        ss += s * s;
        cs += c * s;
        xc += x[i] * c;
        xs += x[i] * s;
    }
    double det = cc * ss - cs * cs, a = (xc * ss - xs * cs) / det, b = (xs * cc - xc * cs) / det;
    return a - I * b; /* x ~ Re(z e^{jwt}) */
}

/* ---- PRNG ------------------------------------------------------------------------------ */

static void rng_reference_sequence_and_statistics(void **state)
{
    (void)state;
    /* the reference xoshiro256** from state {1, 2, 3, 4} */
    gb_rng r = {{1, 2, 3, 4}, 0, 0.0};
    const uint64_t want[4] = {11520ULL, 0ULL, 1509978240ULL, 1215971899390074240ULL};
    for (int i = 0; i < 4; i++)
        assert_true(gb_rng_u64(&r) == want[i]);

    /* same (seed, stream): the same sequence; another stream or seed: another */
    gb_rng a, b, c, d;
    gb_rng_seed(&a, 1, 7);
    gb_rng_seed(&b, 1, 7);
    gb_rng_seed(&c, 1, 8);
    gb_rng_seed(&d, 2, 7);
    int same = 1, diff_stream = 0, diff_seed = 0;
    for (int i = 0; i < 1000; i++) {
        uint64_t x = gb_rng_u64(&a), y = gb_rng_u64(&b), z = gb_rng_u64(&c), w = gb_rng_u64(&d);
        same &= x == y;
        diff_stream += x != z;
        diff_seed += x != w;
    }
    assert_true(same);
    assert_int_equal(diff_stream, 1000);
    assert_int_equal(diff_seed, 1000);

    /* uniform [0, 1): mean 1/2, variance 1/12; normal: mean 0, variance 1, fourth
     * moment 3. n = 2e5: 5 standard errors are 3.2e-3, 6.5e-4, 1.1e-2, 1.6e-2, 0.08 */
    gb_rng_seed(&a, 42, 0);
    const int n = 200000;
    double su = 0, su2 = 0, sn = 0, sn2 = 0, sn4 = 0, lo = 1, hi = 0;
    for (int i = 0; i < n; i++) {
        double u = gb_rng_uniform(&a);
        lo = fmin(lo, u);
        hi = fmax(hi, u);
        su += u;
        su2 += u * u;
        double g = gb_rng_normal(&a);
        sn += g;
        sn2 += g * g;
        sn4 += g * g * g * g;
    }
    assert_true(lo >= 0.0 && hi < 1.0);
    assert_close(su / n, 0.5, 3.2e-3, 0);
    assert_close(su2 / n - (su / n) * (su / n), 1.0 / 12.0, 6.5e-4, 0);
    assert_close(sn / n, 0.0, 1.1e-2, 0);
    assert_close(sn2 / n, 1.0, 1.6e-2, 0);
    assert_close(sn4 / n, 3.0, 0.08, 0);
}

/* ---- housing path ------------------------------------------------------------------------ */

static gb_housing_options housing_example(void)
{
    gb_housing_options o;
    memset(&o, 0, sizeof o);
    o.effective_mass_kg = 0.8;
    o.n_modes = 2;
    o.modes[0] = (gb_housing_mode){1850.0, 0.03, 0.6};
    o.modes[1] = (gb_housing_mode){4300.0, 0.02, 0.9};
    o.highpass_Hz = 1.0;
    return o;
}

static void housing_gain_at_known_frequencies(void **state)
{
    (void)state;
    const double fs = 25600.0;
    gb_housing_options o = housing_example();
    gb_housing *h = gb_housing_create(&o, fs);
    assert_non_null(h);
    const size_t n = (size_t)(3 * fs), i0 = (size_t)(1.5 * fs);
    double *f = malloc(n * sizeof *f), *a = malloc(n * sizeof *a);
    assert_non_null(f);
    assert_non_null(a);
    /* 30 Hz: the mass line 1/m_eff, less the AC coupling |j f/(f_c + j f)| = 0.99944,
     * plus the modes' (f/f_r)^2 m_eff/m_r = 3.9e-4. The bilinear transform pre-warped at
     * f_r shows each mode the frequency f x/tan(x), x = pi f_r / fs (1.7 % and 9 % low
     * for the two modes), which takes 2 x 1.7 % and 2 x 9 % of their shares off: 2e-5,
     * so the closed form holds to 5e-5. Then the resonance itself (pre-warped: the
     * digital peak is exact) and 8 kHz, where warping is large: the measured response
     * equals the planned filter's digital response, and the analogue one to the warping */
    const double freqs[3] = {30.0, 1850.0, 8000.0}, analog_tol[3] = {5e-5, 1e-3, 0.2};
    for (int k = 0; k < 3; k++) {
        for (size_t i = 0; i < n; i++)
            f[i] = 200.0 + 10.0 * sin(2 * M_PI * freqs[k] * (double)i / fs);
        assert_int_equal(gb_housing_execute(h, f, a, n), GB_OK);
        /* the signal is 10 sin = Re(-10 j e^{jwt}) */
        double complex z = tone_fit(a, i0, n, fs, freqs[k]) / (-10.0 * I);
        double re, im, are, aim;
        assert_int_equal(gb_housing_response(h, freqs[k], &re, &im), GB_OK);
        assert_int_equal(gb_housing_options_response(&o, freqs[k], &are, &aim), GB_OK);
        assert_close(creal(z), re, 1e-6 * cabs(z), 0);
        assert_close(cimag(z), im, 1e-6 * cabs(z), 0);
        assert_close(hypot(re, im), hypot(are, aim), 0, analog_tol[k]);
        if (k == 0) {
            double ac = 30.0 / hypot(1.0, 30.0);
            assert_close(hypot(re, im), ac / 0.8 * (1.0 + 0.8 / 0.6 * pow(30.0 / 1850, 2) +
                                                    0.8 / 0.9 * pow(30.0 / 4300, 2)), 0, 5e-5);
            /* the AC coupling leads by atan(f_c / f) */
            assert_close(atan2(im, re), atan(1.0 / 30.0), 1e-4, 0);
        }
        if (k == 1) {
            /* at the resonance the mode adds -j / (2 zeta m_r): |A| ~ 1/(0.06 * 0.6) */
            assert_true(hypot(re, im) > 20.0);
        }
    }
    /* a constant force leaves nothing (AC coupling, settled start) */
    for (size_t i = 0; i < n; i++)
        f[i] = 190.0;
    assert_int_equal(gb_housing_execute(h, f, a, n), GB_OK);
    double peak = 0;
    for (size_t i = 0; i < n; i++)
        peak = fmax(peak, fabs(a[i]));
    assert_true(peak < 1e-9);
    /* in place */
    for (size_t i = 0; i < n; i++)
        f[i] = sin(2 * M_PI * 30.0 * (double)i / fs);
    assert_int_equal(gb_housing_execute(h, f, a, n), GB_OK);
    assert_int_equal(gb_housing_execute(h, f, f, n), GB_OK);
    assert_memory_equal(f, a, n * sizeof *f);
    free(f);
    free(a);
    gb_housing_destroy(h);
    gb_housing_destroy(NULL);
}

static void housing_refuses_bad_input(void **state)
{
    (void)state;
    gb_housing_options o = housing_example();
    o.effective_mass_kg = 0.0;
    assert_null(gb_housing_create(&o, 25600.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o = housing_example();
    o.modes[1].frequency_Hz = 13000.0; /* above Nyquist */
    assert_null(gb_housing_create(&o, 25600.0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o = housing_example();
    o.modes[0].damping_ratio = 1.5;
    assert_null(gb_housing_create(&o, 25600.0));
    o = housing_example();
    o.n_modes = GB_HOUSING_MAX_MODES + 1;
    assert_null(gb_housing_create(&o, 25600.0));
    o = housing_example();
    assert_null(gb_housing_create(&o, -1.0));
    assert_null(gb_housing_create(NULL, 25600.0));
    gb_housing *h = gb_housing_create(&o, 25600.0);
    double x[4] = {1, 2, NAN, 4}, y[4], re, im;
    assert_int_equal(gb_housing_execute(h, x, y, 4), GB_EDATA);
    assert_int_equal(gb_housing_execute(h, NULL, y, 4), GB_EINVAL);
    assert_int_equal(gb_housing_execute(h, x, y, 0), GB_OK);
    assert_int_equal(gb_housing_response(h, 20000.0, &re, &im), GB_EINVAL);
    assert_int_equal(gb_housing_options_response(&o, -1.0, &re, &im), GB_EINVAL);
    gb_housing_destroy(h);
}

/* ---- ADC ----------------------------------------------------------------------------------- */

static void adc_rounds_to_the_lsb_and_clips(void **state)
{
    (void)state;
    /* 24 bit over +-1024: LSB 2^-13 */
    const double lsb = ldexp(1.0, -13);
    double x[7] = {0.3 * lsb, 0.7 * lsb, -1.6 * lsb, 2000.0, -2000.0, NAN, 1023.9999};
    size_t clipped = 99;
    assert_int_equal(gb_adc_quantize(x, 7, 1024.0, 24, &clipped), GB_OK);
    assert_true(x[0] == 0.0);
    assert_true(x[1] == lsb);
    assert_true(x[2] == -2 * lsb);
    assert_true(x[3] == 1024.0 - lsb);
    assert_true(x[4] == -1024.0);
    assert_true(isnan(x[5]));
    assert_true(x[6] == 1024.0 - lsb);
    assert_int_equal(clipped, 2);
    /* a power-of-two full scale: every code survives float32 exactly */
    for (int i = 0; i < 5; i++)
        assert_true((double)(float)x[i] == x[i]);
    assert_int_equal(gb_adc_quantize(x, 7, 0.0, 24, NULL), GB_EINVAL);
    assert_int_equal(gb_adc_quantize(x, 7, 1.0, 1, NULL), GB_EINVAL);
    assert_int_equal(gb_adc_quantize(NULL, 7, 1.0, 24, NULL), GB_EINVAL);
}

/* ---- tapes -------------------------------------------------------------------------------- */

static void tape_has_its_joint_and_printing_errors(void **state)
{
    (void)state;
    gb_rng r;
    gb_rng_seed(&r, 5, 0);
    const int ppr = 215;
    double a[215];
    gb_tape_errors e = {0.03, 0.003};
    assert_int_equal(gb_tape_synth_angles(ppr, &e, &r, a), GB_OK);
    const double pitch = 2 * M_PI / (ppr - 0.03);
    assert_true(a[0] == 0.0);
    for (int k = 1; k < ppr; k++)
        assert_true(a[k] > a[k - 1]);
    /* the joint stripe (last) is 3 % short, give or take two edges' printing errors */
    double joint = 2 * M_PI - a[ppr - 1];
    assert_close(joint, 0.97 * pitch, 5 * sqrt(2.0) * 0.003 * pitch, 0);
    /* printing errors: the edges about k * pitch are e_k - e_0 (edge 0 is the zero);
     * their sample standard deviation over k is 0.003 pitch, within 3 standard errors
     * of 214 deviates (3 / sqrt(428) = 15 %; the 3-sigma clipping takes 1.5 % off) */
    double s1 = 0, s2 = 0;
    for (int k = 1; k < ppr; k++) {
        double d = a[k] - k * pitch;
        s1 += d;
        s2 += d * d;
    }
    double sd = sqrt((s2 - s1 * s1 / (ppr - 1)) / (ppr - 2));
    assert_close(sd, 0.003 * pitch, 0, 0.15);
    /* ideal tape */
    gb_tape_errors none = {0, 0};
    assert_int_equal(gb_tape_synth_angles(25, &none, &r, a), GB_OK);
    for (int k = 0; k < 25; k++)
        assert_close(a[k], 2 * M_PI * k / 25, 1e-14, 0);
    /* refusals */
    gb_tape_errors bad = {0.6, 0};
    assert_int_equal(gb_tape_synth_angles(25, &bad, &r, a), GB_EINVAL);
    bad = (gb_tape_errors){0.01, 0.2};
    assert_int_equal(gb_tape_synth_angles(25, &bad, &r, a), GB_EINVAL);
    assert_int_equal(gb_tape_synth_angles(1, &e, &r, a), GB_EINVAL);
}

/* The stripe geometry gb_tape_estimate finds in the calibration recording against the
 * generator's tapes: edge k of the recording is stripe (offset + k) mod ppr. */
static double tape_error_rms(const gb_recording *cal, const char *name, const double *truth, int ppr,
                             double *joint_est)
{
    gb_channel ch = get(cal, name);
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    double *t = NULL, *est = malloc((size_t)ppr * sizeof *est);
    size_t n = 0;
    assert_int_equal(gb_edges_detect(ch.data, ch.length, ch.sample_rate, &eo, &t, &n), GB_OK);
    assert_int_equal(gb_tape_estimate(t, n, ppr, est), GB_OK);
    int off = -1;
    assert_int_equal(gb_tape_match(truth, ppr, t, n, &off), GB_OK);
    double ss = 0;
    *joint_est = NAN;
    for (int k = 0; k < ppr; k++) {
        int s = (off + k) % ppr;
        double tr = truth[s] - truth[off];
        if (tr < 0)
            tr += 2 * M_PI;
        ss += pow(est[k] - tr, 2);
        /* the joint stripe runs from stripe ppr - 1 to stripe 0 */
        if (s == ppr - 1)
            *joint_est = (k + 1 < ppr ? est[k + 1] : 2 * M_PI) - est[k];
    }
    free(t);
    free(est);
    return sqrt(ss / ppr);
}

static void calibration_tapes_are_recovered_by_tape_estimate(void **state)
{
    (void)state;
    gb_synth_config cfg;
    gb_synth_config_init(&cfg);
    gb_recording *cal = NULL;
    assert_int_equal(gb_synth_calibration_recording(&cfg, &model, &cal), GB_OK);
    assert_int_equal(gb_recording_count(cal), 2);
    assert_int_equal(get(cal, "tach_worm").ppr, 25);
    assert_int_equal(get(cal, "tach_gear").ppr, 215);
    assert_int_equal(get(cal, "tach_worm").length, (size_t)(5 * 25600));
    double w[25], g[215], pw, pg, jw, jg;
    assert_int_equal(gb_synth_tapes(&cfg, 25, 215, w, g, &pw, &pg), GB_OK);
    /* Timing: 0.5 mV of noise on a 4.2 V edge of ~1 sample rise gives ~1e-4 sample of
     * jitter per edge (4e-9 s: 2e-7 rad on the worm at 1200 rpm, 7e-9 rad on the gear),
     * averaged over 100 worm / 3.3 gear revolutions; the worm edges also carry the
     * ringing of their neighbours (the stripes are 21 samples apart at 1200 rpm, inside
     * the 32-sample filter), which depends on the stripe widths: measured 4e-7 rad rms.
     * The bound is 3e-6 rad on the worm, 1e-6 rad on the gear: 0.4 % and 2 % of the
     * printing errors (7.5e-4 and 8.8e-5 rad) they recover. */
    double ew = tape_error_rms(cal, "tach_worm", w, 25, &jw);
    double eg = tape_error_rms(cal, "tach_gear", g, 215, &jg);
    assert_true(ew < 3e-6);
    assert_true(eg < 1e-6);
    assert_close(jw, 2 * M_PI - w[24], 1e-5, 0);
    assert_close(jg, 2 * M_PI - g[214], 3e-6, 0);
    /* the joints are what they should be: 3 % and 2 % short of the printed pitch */
    assert_close(jw / (2 * M_PI / (25 - 0.03)), 0.97, 0.015, 0);
    assert_close(jg / (2 * M_PI / (215 - 0.02)), 0.98, 0.015, 0);
    gb_recording_destroy(cal);
}

/* ---- bench recordings ------------------------------------------------------------------------ */

/* a short one-test configuration: 2100 rpm (35 rev/s), 8 N m */
static void short_config(gb_synth_config *cfg, double seconds, double ripple_pct, double order)
{
    gb_synth_config_init(cfg);
    cfg->n_tests = 1;
    memset(&cfg->tests[0], 0, sizeof cfg->tests[0]);
    snprintf(cfg->tests[0].name, sizeof cfg->tests[0].name, "short");
    cfg->tests[0].worm_speed_rpm = 2100;
    cfg->tests[0].gear_torque_Nm = 8;
    cfg->tests[0].ripple_pct = ripple_pct;
    cfg->tests[0].ripple_order = order;
    cfg->duration_s = seconds;
}

static gb_recording *bench(const gb_synth_config *cfg, size_t i)
{
    gb_params truth;
    assert_int_equal(gb_synth_truth(cfg, &model, &truth), GB_OK);
    gb_recording *rec = NULL;
    if (gb_synth_bench_recording(cfg, &truth, i, &rec, NULL, NULL) != GB_OK)
        fail_msg("%s", gb_error_message());
    return rec;
}

static void bench_recording_layout(void **state)
{
    (void)state;
    gb_synth_config cfg;
    short_config(&cfg, 0.5, 0.1, 2.0);
    gb_recording *rec = bench(&cfg, 0);
    static const char *const names[8] = {"tach_worm", "tach_gear", "acc_worm_x", "acc_worm_y",
                                         "acc_worm_z", "acc_gear_x", "acc_gear_y", "acc_gear_z"};
    assert_int_equal(gb_recording_count(rec), 8);
    for (int c = 0; c < 8; c++) {
        gb_channel ch;
        assert_int_equal(gb_recording_channel(rec, (size_t)c, &ch), GB_OK);
        assert_string_equal(ch.name, names[c]);
        assert_string_equal(ch.unit, c < 2 ? "V" : "m/s^2");
        assert_true(ch.sample_rate == 25600.0);
        assert_int_equal(ch.length, 12800);
        assert_int_equal(ch.ppr, c == 0 ? 25 : c == 1 ? 215 : 0);
        /* quantised: every value is a whole number of LSBs */
        double lsb = ldexp(c < 2 ? 8.0 : 1024.0, -23);
        for (size_t i = 0; i < ch.length; i++)
            if (ch.data[i] / lsb != nearbyint(ch.data[i] / lsb))
                fail_msg("%s[%zu] = %.17g is not a multiple of the LSB", ch.name, i, ch.data[i]);
    }
    double v;
    const char *s;
    assert_int_equal(gb_recording_get_meta_number(rec, "speed_rpm", &v), GB_OK);
    assert_true(v == 2100.0);
    assert_int_equal(gb_recording_get_meta_number(rec, "torque_Nm", &v), GB_OK);
    assert_true(v == 8.0);
    assert_int_equal(gb_recording_get_meta_number(rec, "seed", &v), GB_OK);
    assert_true(v == 1.0);
    assert_int_equal(gb_recording_get_meta_number(rec, "generator_version", &v), GB_OK);
    assert_true(v == GB_SYNTH_VERSION);
    assert_int_equal(gb_recording_get_meta_string(rec, "generator", &s), GB_OK);
    assert_string_equal(s, "gearbench synth");
    assert_int_equal(gb_recording_get_meta_string(rec, "description", &s), GB_OK);
    assert_non_null(strstr(s, "synthetic"));
    assert_int_equal(gb_recording_get_meta_string(rec, "true_gearbox_deviations", &s), GB_OK);
    assert_non_null(strstr(s, "friction.mu=0.056"));
    gb_recording_destroy(rec);
}

static void same_seed_same_bytes_other_seed_other_noise(void **state)
{
    (void)state;
    gb_synth_config cfg;
    short_config(&cfg, 0.3, 0.05, 2.0);
    /* a second test behind it, to show that a test's data do not depend on the others */
    cfg.tests[1] = cfg.tests[0];
    snprintf(cfg.tests[1].name, sizeof cfg.tests[1].name, "other");
    cfg.tests[1].worm_speed_rpm = 1800;
    cfg.n_tests = 2;
    gb_recording *a = bench(&cfg, 0), *b = bench(&cfg, 0), *o = bench(&cfg, 1);
    cfg.seed = 2;
    gb_recording *c = bench(&cfg, 0);
    for (size_t k = 0; k < 8; k++) {
        gb_channel ca, cb, cc;
        gb_recording_channel(a, k, &ca);
        gb_recording_channel(b, k, &cb);
        gb_recording_channel(c, k, &cc);
        assert_int_equal(ca.length, cb.length);
        assert_memory_equal(ca.data, cb.data, ca.length * sizeof *ca.data);
        /* another seed: other tapes, noise, phases and settling: most samples differ */
        size_t differ = 0;
        for (size_t i = 0; i < ca.length; i++)
            differ += ca.data[i] != cc.data[i];
        assert_true(differ > ca.length / 2);
    }
    /* test 1 is another operating point, not a copy of test 0 */
    gb_channel x0 = get(a, "acc_worm_y"), x1 = get(o, "acc_worm_y");
    assert_true(memcmp(x0.data, x1.data, x0.length * sizeof *x0.data) != 0);
    gb_recording_destroy(a);
    gb_recording_destroy(b);
    gb_recording_destroy(c);
    gb_recording_destroy(o);
}

/* The IAS through the calibrated worm tape shows the motor ripple: speed (1 + a
 * cos(order Omega t)), seen by the elapsed-time IAS over one pulse interval dt as the
 * mean over it, attenuated by sinc(pi f dt). */
static void motor_ripple_is_in_the_ias(void **state)
{
    (void)state;
    gb_synth_config cfg;
    short_config(&cfg, 1.0, 0.5, 2.0);
    gb_recording *rec = bench(&cfg, 0), *cal = NULL;
    gb_params truth;
    gb_synth_truth(&cfg, &model, &truth);
    assert_int_equal(gb_synth_calibration_recording(&cfg, &truth, &cal), GB_OK);
    /* the worm tape's geometry from the calibration */
    gb_channel cw = get(cal, "tach_worm");
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    double *t = NULL, tape[25];
    size_t n = 0;
    assert_int_equal(gb_edges_detect(cw.data, cw.length, cw.sample_rate, &eo, &t, &n), GB_OK);
    assert_int_equal(gb_tape_estimate(t, n, 25, tape), GB_OK);
    free(t);

    gb_channel tw = get(rec, "tach_worm");
    for (int calibrated = 0; calibrated < 2; calibrated++) {
        gb_tach_options to;
        gb_tach_options_init(&to, 25);
        to.tape_angles = calibrated ? tape : NULL;
        gb_tach *tach = gb_tach_from_pulses(tw.data, tw.length, tw.sample_rate, &to);
        assert_non_null(tach);
        double *tm = NULL, *rpm = NULL;
        size_t m = 0;
        assert_int_equal(gb_tach_ias(tach, &tm, &rpm, &m), GB_OK);
        if (calibrated) {
            /* 70 Hz ripple of 0.5 % of 2100 rpm = 10.5 rpm, the IAS over 1/875 s:
             * sinc(pi 70 / 875) = 0.98953; least squares on the IAS samples at their
             * midpoints (non-uniform in time by the ripple itself: 0.5 %) */
            double f = 2 * 2100.0 / 60.0, dt = 1.0 / (25 * 35.0), x = M_PI * f * dt;
            double cc = 0, ss = 0, cs = 0, yc = 0, ys = 0, mean = 0;
            for (size_t i = 0; i < m; i++)
                mean += rpm[i];
            mean /= (double)m;
            for (size_t i = 0; i < m; i++) {
                double c = cos(2 * M_PI * f * tm[i]), s = sin(2 * M_PI * f * tm[i]);
                cc += c * c;
                ss += s * s;
                cs += c * s;
                yc += (rpm[i] - mean) * c;
                ys += (rpm[i] - mean) * s;
            }
            double det = cc * ss - cs * cs;
            double amp = hypot((yc * ss - ys * cs) / det, (ys * cc - yc * cs) / det);
            assert_close(mean, 2100.0, 0.05, 0);
            assert_close(amp, 10.5 * sin(x) / x, 0, 0.01);
            /* and nothing left at 1.3 times the frequency */
            double c2 = 0, s2 = 0;
            for (size_t i = 0; i < m; i++) {
                c2 += (rpm[i] - mean) * cos(2.6 * M_PI * f * tm[i]);
                s2 += (rpm[i] - mean) * sin(2.6 * M_PI * f * tm[i]);
            }
            assert_true(2 * hypot(c2, s2) / (double)m < 0.05 * amp);
        } else {
            /* the uncorrected tape: once per revolution the 3 % short joint stripe reads
             * as a 3 % speed spike, every 25 intervals */
            double mx = 0;
            size_t at = 0;
            for (size_t i = 0; i < m; i++)
                if (rpm[i] > mx) {
                    mx = rpm[i];
                    at = i;
                }
            assert_close(mx / 2100.0, (25 - 0.03) / (25 * 0.97), 0.012, 0);
            for (size_t i = at % 25; i < m; i += 25)
                assert_true(rpm[i] > 2100.0 * 1.015);
        }
        free(tm);
        free(rpm);
        gb_tach_destroy(tach);
    }
    gb_recording_destroy(rec);
    gb_recording_destroy(cal);
}

/* The accelerometers' 50 Hz line pick-up, and its third harmonic, in the spectrum. */
static void line_frequency_is_in_the_spectrum(void **state)
{
    (void)state;
    gb_synth_config cfg;
    short_config(&cfg, 1.0, 0.0, 0.0);
    cfg.tests[0].worm_speed_rpm = 1200;  /* 20 Hz: 50 and 150 Hz are half orders */
    gb_recording *rec = bench(&cfg, 0);
    gb_channel x = get(rec, "acc_gear_z");
    /* a whole number of line periods: the DFT bin at 50 Hz; everything periodic with
     * the worm (20 Hz harmonics) is orthogonal to it over 1 s, the bearing tone (71.4 Hz)
     * leaks 2e-4 / (pi 21.4) ~ 3e-6 on the gear accelerometer, the fan (137 Hz)
     * 6e-4 / (pi 87) ~ 2e-6 and the noise 3e-4 sqrt(2 / 25600) = 2.7e-6: 2 % of the
     * 2e-3 and 7e-4 m/s^2 of the line */
    for (int h = 1; h <= 3; h += 2) {
        double complex z = 0;
        double f = 50.0 * h;
        for (size_t i = 0; i < x.length; i++)
            z += x.data[i] * cexp(-I * 2 * M_PI * f * (double)i / x.sample_rate);
        double amp = 2 * cabs(z) / (double)x.length;
        assert_close(amp, cfg.line_amplitude[h - 1], 0, 0.02);
    }
    /* at 55 Hz, between the worm's harmonics and the line's: noise and leakage only */
    double complex z = 0;
    for (size_t i = 0; i < x.length; i++)
        z += x.data[i] * cexp(-I * 2 * M_PI * 55.0 * (double)i / x.sample_rate);
    assert_true(2 * cabs(z) / (double)x.length < 1e-4);
    gb_recording_destroy(rec);
}

/* TE of a recording, both tapes either as calibrated from `cal` or taken as ideal:
 * the TSA over the worm revolutions (S = 256) and its orders. */
static void te_of(const gb_recording *rec, const gb_recording *cal, const gb_params *p,
                  double *tsa, double *orders)
{
    const size_t S = 256;
    double tape_w[25], tape_g[215];
    gb_edge_options eo;
    gb_edge_options_init(&eo);
    for (int shaft = 0; shaft < 2 && cal != NULL; shaft++) {
        gb_channel c = get(cal, shaft ? "tach_gear" : "tach_worm");
        double *t = NULL;
        size_t n = 0;
        assert_int_equal(gb_edges_detect(c.data, c.length, c.sample_rate, &eo, &t, &n), GB_OK);
        assert_int_equal(gb_tape_estimate(t, n, shaft ? 215 : 25, shaft ? tape_g : tape_w), GB_OK);
        free(t);
    }
    gb_tach *tach[2];
    for (int shaft = 0; shaft < 2; shaft++) {
        gb_channel c = get(rec, shaft ? "tach_gear" : "tach_worm");
        gb_tach_options to;
        gb_tach_options_init(&to, shaft ? 215 : 25);
        to.tape_angles = cal ? (shaft ? tape_g : tape_w) : NULL;
        tach[shaft] = gb_tach_from_pulses(c.data, c.length, c.sample_rate, &to);
        if (tach[shaft] == NULL)
            fail_msg("%s", gb_error_message());
    }
    double th0, *tq = NULL;
    size_t revs = 0;
    assert_int_equal(gb_tach_angle_grid(tach[0], S, 0.01, &th0, &revs, &tq), GB_OK);
    /* the revolutions inside the gear tach's edges */
    double g0, g1;
    gb_shaft_angle_range(gb_tach_shaft_angle(tach[1]), &g0, &g1, NULL, NULL);
    size_t r0 = 0, r1 = revs;
    while (r0 < r1 && tq[r0 * S] < g0)
        r0++;
    while (r1 > r0 && tq[r1 * S - 1] > g1)
        r1--;
    assert_true(r1 - r0 >= 40);
    gb_te_geometry geom = {p->pressure_angle_rad, NAN, p->worm_radius_m, p->gear_radius_m,
                           p->worm_starts, p->gear_teeth};
    double *te = malloc((r1 - r0) * S * sizeof *te);
    assert_int_equal(gb_te_compute(tach[0], tach[1], &geom, tq + r0 * S, (r1 - r0) * S, te), GB_OK);
    assert_int_equal(gb_tsa_compute(te, r1 - r0, S, tsa), GB_OK);
    gb_orders *o = gb_orders_create(S);
    assert_int_equal(gb_orders_execute(o, tsa, orders, NULL), GB_OK);
    gb_orders_destroy(o);
    free(te);
    free(tq);
    gb_tach_destroy(tach[0]);
    gb_tach_destroy(tach[1]);
}

/* With both tapes' geometry from the calibration (matched to the test by
 * gb_tape_match inside the tachs), the bench TE is the true gearbox's TE; without, the
 * tape errors swamp it: the joint alone is a 2 % stripe on the gear, a sawtooth of
 * 0.01 * 2 pi / 215 rad over the gear revolution whose gear order 30 (the worm's mesh
 * order) is ~1e-7 m, ten times the TE. */
static void calibration_and_tape_match_restore_the_te(void **state)
{
    (void)state;
    gb_synth_config cfg;
    gb_synth_config_init(&cfg);
    const size_t it = 8; /* 2100rpm_12Nm: 68 worm revolutions, 2.27 gear revolutions */
    assert_string_equal(cfg.tests[it].name, "2100rpm_12Nm");
    gb_params truth;
    assert_int_equal(gb_synth_truth(&cfg, &model, &truth), GB_OK);
    gb_recording *rec = NULL, *cal = NULL, *ideal = NULL;
    assert_int_equal(gb_synth_bench_recording(&cfg, &truth, it, &rec, NULL, NULL), GB_OK);
    assert_int_equal(gb_synth_calibration_recording(&cfg, &truth, &cal), GB_OK);
    /* the true gearbox through ideal tapes (the numerical bench), same ripple */
    gb_params p = truth;
    p.worm_speed_rad_s = 2100 * 2 * M_PI / 60;
    p.gear_torque_Nm = 12;
    p.speed_ripple_fraction = cfg.tests[it].ripple_pct / 100;
    p.speed_ripple_order = cfg.tests[it].ripple_order;
    p.duration_s = 1.94;
    assert_int_equal(gb_simulate(&p, &ideal, NULL, NULL), GB_OK);

    double te_b[256], o_b[128], te_i[256], o_i[128], te_u[256], o_u[128];
    te_of(rec, cal, &truth, te_b, o_b);
    te_of(ideal, NULL, &truth, te_i, o_i);
    te_of(rec, NULL, &truth, te_u, o_u);
    /* calibrated: the mesh order (~7e-8 m) within 3 %, the shape within correlation
     * 0.98 (the calibration's residual ~2e-9 m and the DAQ's edge ringing at 2100 rpm
     * against the 1200 rpm calibration) */
    assert_close(o_b[1], o_i[1], 0, 0.03);
    gb_shape_metrics m;
    assert_int_equal(gb_shape_compare(te_b, te_i, 256, &m, NULL), GB_OK);
    assert_true(m.correlation > 0.98);
    /* uncalibrated: more than 3 times off at the mesh order */
    assert_true(o_u[1] > 3 * o_i[1]);
    assert_int_equal(gb_shape_compare(te_u, te_i, 256, &m, NULL), GB_OK);
    assert_true(m.nrmse > 0.1);
    gb_recording_destroy(rec);
    gb_recording_destroy(cal);
    gb_recording_destroy(ideal);
}

/* ---- the campaign folder ----------------------------------------------------------------- */

static void shipped_campaign_regenerates_bit_for_bit(void **state)
{
    (void)state;
    const char *name = "1200rpm_4Nm";
    char shipped[GB_PATH_MAX];
    snprintf(shipped, sizeof shipped, "%s/datasets/campaign/bench/%s.h5", gb_test_source_dir(), name);
    gb_synth_config cfg;
    gb_synth_config_init(&cfg);
    gb_synth_campaign_options opt;
    gb_synth_campaign_options_init(&opt);
    opt.params_path = params_path;
    const char *sel[1] = {name};
    opt.tests = sel;
    opt.n_tests = 1;
    char *dir = strdup(gb_test_path(tmp, "regen"));
    size_t bytes = 0;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, dir, &bytes), GB_OK);
    assert_true(bytes > 100000);
    char path[GB_PATH_MAX];
    snprintf(path, sizeof path, "%s/bench/%s.h5", dir, name);
    gb_recording *a = gb_recording_read(shipped, NULL), *b = gb_recording_read(path, NULL);
    if (a == NULL)
        fail_msg("the shipped campaign: %s", gb_error_message());
    assert_non_null(b);
    assert_int_equal(gb_recording_count(a), gb_recording_count(b));
    for (size_t k = 0; k < gb_recording_count(a); k++) {
        gb_channel ca, cb;
        gb_recording_channel(a, k, &ca);
        gb_recording_channel(b, k, &cb);
        assert_string_equal(ca.name, cb.name);
        assert_int_equal(ca.length, cb.length);
        assert_int_equal(ca.ppr, cb.ppr);
        for (size_t i = 0; i < ca.length; i++)
            if (ca.data[i] != cb.data[i])
                fail_msg("%s differs from the shipped file at sample %zu: %.9g vs %.9g", ca.name, i,
                         cb.data[i], ca.data[i]);
    }
    double s1, s2;
    assert_int_equal(gb_recording_get_meta_number(a, "settle_s", &s1), GB_OK);
    assert_int_equal(gb_recording_get_meta_number(b, "settle_s", &s2), GB_OK);
    assert_true(s1 == s2);
    gb_recording_destroy(a);
    gb_recording_destroy(b);
    /* only that recording and campaign.ini were written */
    struct stat st;
    snprintf(path, sizeof path, "%s/calibration.h5", dir);
    assert_int_not_equal(stat(path, &st), 0);
    snprintf(path, sizeof path, "%s/bench/1200rpm_8Nm.h5", dir);
    assert_int_not_equal(stat(path, &st), 0);
    /* the campaign file describes the whole campaign and loads */
    snprintf(path, sizeof path, "%s/campaign.ini", dir);
    gb_campaign *c = gb_campaign_load(path);
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(c->n_tests, 9);
    assert_int_equal(c->n_pairs, 6);
    assert_non_null(c->tape_calibration);
    assert_string_equal(c->tests[0].name, "1200rpm_4Nm");
    assert_true(c->tests[8].worm_speed_rpm == 2100.0 && c->tests[8].gear_torque_Nm == 12.0);
    assert_true(c->params.mu == model.mu); /* the model, not the true gearbox */
    gb_campaign_destroy(c);
    free(dir);
}

static void campaign_failure_paths(void **state)
{
    (void)state;
    gb_synth_config cfg;
    gb_synth_config_init(&cfg);
    gb_synth_campaign_options opt;
    gb_synth_campaign_options_init(&opt);
    opt.params_path = params_path;
    const char *unknown[1] = {"1500rpm_4Nm"}, *twice[2] = {"calibration", "calibration"};
    opt.tests = unknown;
    opt.n_tests = 1;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_ENOTFOUND);
    assert_non_null(strstr(gb_error_message(), "1500rpm_4Nm"));
    opt.tests = twice;
    opt.n_tests = 2;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_EINVAL);
    opt.n_tests = 0;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_EINVAL);
    /* a folder that cannot be created: under a file */
    FILE *f = fopen(gb_test_path(tmp, "afile"), "w");
    assert_non_null(f);
    fclose(f);
    opt.tests = twice;
    opt.n_tests = 1;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "afile/sub"), NULL),
                     GB_ECANTCREAT);
    /* a bad --set, a missing parameter file, a bad deviation */
    const char *bad_set[1] = {"friction.mu=-1"};
    opt.sets = bad_set;
    opt.n_sets = 1;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_ECONFIG);
    opt.n_sets = 0;
    opt.params_path = gb_test_path(tmp, "missing.ini");
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_ENOINPUT);
    opt.params_path = params_path;
    snprintf(cfg.deviations[0], sizeof cfg.deviations[0], "friction.nu=1");
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "friction.nu"));
    gb_synth_config_init(&cfg);
    cfg.duration_s = -1;
    assert_int_equal(gb_synth_campaign(&cfg, &opt, gb_test_path(tmp, "x"), NULL), GB_EINVAL);
    gb_synth_config_init(&cfg);
    gb_params truth;
    gb_synth_truth(&cfg, &model, &truth);
    gb_recording *rec = NULL;
    assert_int_equal(gb_synth_bench_recording(&cfg, &truth, 99, &rec, NULL, NULL), GB_EINVAL);
    assert_null(rec);
    assert_int_equal(gb_synth_bench_recording(&cfg, NULL, 0, &rec, NULL, NULL), GB_EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rng_reference_sequence_and_statistics),
        cmocka_unit_test(housing_gain_at_known_frequencies),
        cmocka_unit_test(housing_refuses_bad_input),
        cmocka_unit_test(adc_rounds_to_the_lsb_and_clips),
        cmocka_unit_test(tape_has_its_joint_and_printing_errors),
        cmocka_unit_test(calibration_tapes_are_recovered_by_tape_estimate),
        cmocka_unit_test(bench_recording_layout),
        cmocka_unit_test(same_seed_same_bytes_other_seed_other_noise),
        cmocka_unit_test(motor_ripple_is_in_the_ias),
        cmocka_unit_test(line_frequency_is_in_the_spectrum),
        cmocka_unit_test(calibration_and_tape_match_restore_the_te),
        cmocka_unit_test(shipped_campaign_regenerates_bit_for_bit),
        cmocka_unit_test(campaign_failure_paths),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
