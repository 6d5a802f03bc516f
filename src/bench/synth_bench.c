/* The synthetic bench campaign (gearbench/synth.h, docs/synth.md, paper Table 4):
 * the true gearbox (the model's parameters with documented deviations) simulated at each
 * operating point with a motor speed ripple, then what a real bench adds — zebra tapes
 * with a joint and printing errors, band-limited DAQ pulses, the housing path from
 * bearing force to acceleration, line pick-up, bearing tones, sensor noise, 24-bit ADC —
 * and an unloaded calibration recording of the same tapes (docs/tach.md). Seeded, so that
 * `gearbench synth --seed 1` regenerates datasets/campaign/ bit for bit. */
#include "bench/bench_internal.h"
#include "gearbench/synth.h"
#include "gearbench/bench.h"

#include "gearbench/error.h"
#include "gearbench/output.h"
#include "gearbench/tach.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const body_names[2] = {"worm", "gear"};
static const char *const dir_names[3] = {"x", "y", "z"};

static void set_test(gb_synth_test *t, double rpm, double nm, double ripple_pct, double order)
{
    memset(t, 0, sizeof *t);
    snprintf(t->name, sizeof t->name, "%.0frpm_%.0fNm", rpm, nm);
    t->worm_speed_rpm = rpm;
    t->gear_torque_Nm = nm;
    t->ripple_pct = ripple_pct;
    t->ripple_order = order;
    t->ripple_Hz = 0.0;
}

static void set_housing(gb_housing_options *h, double m_eff, double f1, double m1, double f2,
                        double m2)
{
    memset(h, 0, sizeof *h);
    h->effective_mass_kg = m_eff;
    h->n_modes = 2;
    h->modes[0] = (gb_housing_mode){f1, 0.03, m1};
    h->modes[1] = (gb_housing_mode){f2, 0.02, m2};
    h->highpass_Hz = 1.0;
}

int gb_synth_config_init(gb_synth_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->seed = 1;
    cfg->duration_s = 0.0;
    cfg->revolutions = 68.0;
    cfg->settle_s = 0.2;
    /* the paper's Table 4. The motor ripple is locked to the worm (order 2: a coupling
     * misalignment the speed controller fights); the controller holds it at low speed
     * and under load, not at 2100 rpm and 4 N m (paper 5.2.2) */
    static const double rpm[3] = {1200, 1800, 2100}, nm[3] = {4, 8, 12};
    static const double ripple[3][3] = {{0.01, 0.01, 0.01}, {0.02, 0.015, 0.01}, {0.15, 0.04, 0.02}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            set_test(&cfg->tests[cfg->n_tests++], rpm[i], nm[j], ripple[i][j], 2.0);
    /* a run-up at 8 N m, 600 -> 3000 rpm in 6 s (180 worm revolutions, 44 order-tracking
     * windows of 8 revolutions): check 3 (docs/validate.md). No ripple: a speed law has
     * none in the model */
    gb_synth_test *ru = &cfg->tests[cfg->n_tests++];
    set_test(ru, 600.0, 8.0, 0.0, 0.0);
    snprintf(ru->name, sizeof ru->name, "runup_600_3000rpm_8Nm");
    snprintf(ru->speed_profile, sizeof ru->speed_profile, "ramp:600:3000:6");
    /* a real gearbox against its model: masses and inertias are estimates (docs/model.md),
     * the friction is a little higher and the bearings not all alike */
    static const char *const dev[] = {
        "inertia.worm_mass_kg=0.86",
        "inertia.worm_inertia_kgm2=6.3e-5",
        "inertia.gear_mass_kg=0.95",
        "inertia.gear_inertia_kgm2=9.6e-4",
        "friction.mu=0.056",
        "stiffness.bearing_worm_y_N_per_m=8.5e7",
        "stiffness.bearing_gear_z_N_per_m=1.2e8",
    };
    cfg->n_deviations = sizeof dev / sizeof dev[0];
    for (size_t i = 0; i < cfg->n_deviations; i++)
        snprintf(cfg->deviations[i], sizeof cfg->deviations[i], "%s", dev[i]);
    cfg->worm_tape = (gb_tape_errors){0.03, 0.003};
    cfg->gear_tape = (gb_tape_errors){0.02, 0.003};
    cfg->tach_low_V = 0.4;
    cfg->tach_high_V = 4.6;
    cfg->tach_noise_V = 5e-4;
    cfg->tach_hum_V = 2e-3;
    cfg->tach_bandwidth = 0.9;
    cfg->tach_full_scale_V = 8.0;
    /* housing near each bearing: [body][x, y, z] effective mass (kg) and two resonances
     * (Hz, modal mass kg) far above the third mesh harmonic (105 Hz at 2100 rpm) */
    set_housing(&cfg->housing[0][0], 0.9, 1850, 0.6, 4300, 0.9);
    set_housing(&cfg->housing[0][1], 0.75, 2200, 0.5, 5100, 0.8);
    set_housing(&cfg->housing[0][2], 0.8, 1600, 0.7, 3900, 1.0);
    set_housing(&cfg->housing[1][0], 1.1, 1450, 0.8, 3600, 1.1);
    set_housing(&cfg->housing[1][1], 0.95, 2500, 0.6, 4800, 0.9);
    set_housing(&cfg->housing[1][2], 1.0, 1750, 0.7, 4100, 1.0);
    cfg->acc_noise = 3e-4;
    cfg->line_Hz = 50.0;
    static const double line[GB_SYNTH_LINE_HARMONICS] = {2e-3, 1e-3, 7e-4, 2e-4, 3e-4, 1e-4};
    memcpy(cfg->line_amplitude, line, sizeof line);
    /* a worm bearing's outer-race defect (3.57 worm orders, heard mostly near the worm)
     * and the brake's cooling fan at a fixed 137 Hz */
    cfg->n_tones = 2;
    cfg->tones[0] = (gb_synth_tone){0, 3.57, 0.0, {1e-3, 2e-4}};
    cfg->tones[1] = (gb_synth_tone){0, 0.0, 137.0, {6e-4, 6e-4}};
    cfg->acc_full_scale = 1024.0;
    cfg->adc_bits = 24;
    cfg->cal_start_rpm = 1200.0;
    cfg->cal_end_rpm = 1205.0;
    cfg->cal_duration_s = 5.0;
    return GB_OK;
}

int gb_synth_truth(const gb_synth_config *cfg, const gb_params *model, gb_params *truth)
{
    *truth = *model;
    /* The synthetic bench integrates with CVODE whatever the model's default: its
     * recordings (the shipped campaign, regenerated bit for bit) are the generator's,
     * not the model's, and must not move when the default integrator does. */
    truth->integrator = GB_INTEGRATOR_CVODE;
    for (size_t i = 0; i < cfg->n_deviations; i++)
        if (gb_params_set(truth, cfg->deviations[i]) != GB_OK)
            return gb_error_prefix("deviation '%s': ", cfg->deviations[i]);
    return GB_OK;
}

int gb_synth_tapes(const gb_synth_config *cfg, int worm_ppr, int gear_ppr, double *worm,
                   double *gear, double *worm_phase, double *gear_phase)
{
    gb_rng r;
    gb_rng_seed(&r, cfg->seed, GB_SYNTH_STREAM_WORM_TAPE);
    int rc = gb_tape_synth_angles(worm_ppr, &cfg->worm_tape, &r, worm);
    if (rc != GB_OK)
        return gb_error_prefix("worm tape: ");
    *worm_phase = 2.0 * M_PI * gb_rng_uniform(&r);
    gb_rng_seed(&r, cfg->seed, GB_SYNTH_STREAM_GEAR_TAPE);
    rc = gb_tape_synth_angles(gear_ppr, &cfg->gear_tape, &r, gear);
    if (rc != GB_OK)
        return gb_error_prefix("gear tape: ");
    *gear_phase = 2.0 * M_PI * gb_rng_uniform(&r);
    return GB_OK;
}

/* A tach channel: pulses of `tape` from the shaft angle theta[n] (positive along the
 * rotation), DAQ noise and hum, ADC. out[n] is filled. */
static int make_tach(const gb_synth_config *cfg, const double *theta, size_t n, double fs, int ppr,
                     const double *tape, double phase, gb_rng *r, double *out)
{
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, ppr);
    so.stripe_angles = tape;
    so.low = cfg->tach_low_V;
    so.high = cfg->tach_high_V;
    so.bandwidth = cfg->tach_bandwidth;
    so.phase = phase;
    int rc = gb_pulse_synthesize(theta, n, fs, out, n, fs, &so, NULL, NULL);
    if (rc != GB_OK)
        return rc;
    double hum_phase = 2.0 * M_PI * gb_rng_uniform(r);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / fs;
        out[i] += cfg->tach_noise_V * gb_rng_normal(r) +
                  cfg->tach_hum_V * sin(2.0 * M_PI * cfg->line_Hz * t + hum_phase);
    }
    return gb_adc_quantize(out, n, cfg->tach_full_scale_V, cfg->adc_bits, NULL);
}

static int check_config(const gb_synth_config *cfg)
{
    if (!(cfg->duration_s >= 0.0) || !isfinite(cfg->duration_s) ||
        (cfg->duration_s == 0.0 && !(cfg->revolutions >= 1.0 && cfg->revolutions <= 1e5)))
        return gb_error_set(GB_EINVAL, "synth: duration %g s / %g revolutions is not a length",
                            cfg->duration_s, cfg->revolutions);
    if (!(cfg->settle_s >= 0.0) || !isfinite(cfg->settle_s))
        return gb_error_set(GB_EINVAL, "synth: settling time %g s is negative", cfg->settle_s);
    if (cfg->n_tests > GB_SYNTH_MAX_TESTS || cfg->n_deviations > GB_SYNTH_MAX_DEVIATIONS ||
        cfg->n_tones > GB_SYNTH_TONES)
        return gb_error_set(GB_EINVAL, "synth: too many tests, deviations or tones");
    if (!(cfg->acc_noise >= 0.0) || !(cfg->tach_noise_V >= 0.0) || !(cfg->line_Hz > 0.0))
        return gb_error_set(GB_EINVAL, "synth: negative noise or line frequency");
    return GB_OK;
}

/* /meta shared by the test and calibration recordings */
static int common_meta(gb_recording *rec, const gb_synth_config *cfg, const gb_params *truth)
{
    int rc = GB_OK;
    char buf[2048];
#define NUM(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, k, v)
#define STR(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, k, v)
    NUM("seed", (double)cfg->seed);
    STR("generator", "gearbench synth");
    NUM("generator_version", GB_SYNTH_VERSION);
    size_t len = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < cfg->n_deviations && len < sizeof buf; i++)
        len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s", i ? ", " : "", cfg->deviations[i]);
    STR("true_gearbox_deviations", buf);
    NUM("worm_tape_joint_fraction", cfg->worm_tape.joint_fraction);
    NUM("worm_tape_print_sigma", cfg->worm_tape.print_sigma);
    NUM("gear_tape_joint_fraction", cfg->gear_tape.joint_fraction);
    NUM("gear_tape_print_sigma", cfg->gear_tape.print_sigma);
    NUM("tach_noise_V", cfg->tach_noise_V);
    NUM("tach_full_scale_V", cfg->tach_full_scale_V);
    NUM("adc_bits", cfg->adc_bits);
    NUM("sample_rate_Hz", truth->sample_rate_Hz);
#undef NUM
#undef STR
    return rc;
}

static int add_tach_channel(gb_recording *rec, const char *name, double fs, double *data, size_t n,
                            int ppr)
{
    int rc = gb_recording_add_owned(rec, name, "V", fs, data, n);
    if (rc == GB_OK)
        rc = gb_recording_set_ppr(rec, (size_t)gb_recording_find(rec, name), ppr);
    return rc;
}

/* The test's model parameters: the true gearbox at the test's operating point, its
 * ripple, duration and (seeded) settling time. */
static int test_params(const gb_synth_config *cfg, const gb_params *truth, const gb_synth_test *t,
                       gb_rng *r, gb_params *p)
{
    *p = *truth;
    char set[128];
    snprintf(set, sizeof set, "operation.worm_speed_rpm=%.17g", t->worm_speed_rpm);
    int rc = gb_params_set(p, set);
    p->gear_torque_Nm = t->gear_torque_Nm;
    p->speed_ripple_fraction = t->ripple_pct / 100.0;
    p->speed_ripple_order = t->ripple_order;
    p->speed_ripple_Hz = t->ripple_Hz;
    p->duration_s = cfg->duration_s > 0.0 ? cfg->duration_s
                                          : cfg->revolutions * 60.0 / t->worm_speed_rpm;
    p->settle_s = cfg->settle_s + 0.05 * gb_rng_uniform(r);
    if (t->speed_profile[0] != '\0') {
        /* a run-up: the motor's law, recorded for its whole length */
        double v0, v1, secs;
        char tail;
        if (sscanf(t->speed_profile, "ramp:%lf:%lf:%lf%c", &v0, &v1, &secs, &tail) != 3 || !(secs > 0.0))
            return gb_error_set(GB_EINVAL, "test '%s': speed law '%s' is not ramp:RPM0:RPM1:SECONDS",
                                t->name, t->speed_profile);
        if (t->ripple_pct != 0.0)
            return gb_error_set(GB_EINVAL, "test '%s': a run-up has no motor ripple (put it in the "
                                "law's points)", t->name);
        snprintf(p->speed_profile, sizeof p->speed_profile, "%s", t->speed_profile);
        p->duration_s = secs;
    }
    if (rc != GB_OK || gb_params_validate(p) != GB_OK)
        return gb_error_prefix("test '%s': ", t->name);
    return GB_OK;
}

/* The two tachometers of test `index`: the tapes' pulses from the simulated angles,
 * measured positive along each shaft's rotation as the numerical bench measures them
 * (src/bench/tach_pulses.c), with the DAQ's noise, hum and ADC. */
static int bench_tachs(const gb_synth_config *cfg, const gb_params *p, size_t index, const char *test,
                       const gb_channel *thw, const gb_channel *thg, gb_recording *rec)
{
    double *worm_tape = malloc((size_t)p->worm_ppr * sizeof *worm_tape);
    double *gear_tape = malloc((size_t)p->gear_ppr * sizeof *gear_tape);
    const size_t n = thw->length;
    const double fs = thw->sample_rate;
    double *theta = malloc((n > 0 ? n : 1) * sizeof *theta), *buf = NULL;
    double worm_phase, gear_phase;
    int rc = worm_tape == NULL || gear_tape == NULL || theta == NULL
        ? gb_error_set(GB_ENOMEM, "out of memory")
        : gb_synth_tapes(cfg, p->worm_ppr, p->gear_ppr, worm_tape, gear_tape, &worm_phase, &gear_phase);
    for (int shaft = 0; shaft < 2 && rc == GB_OK; shaft++) {
        memcpy(theta, (shaft == 0 ? thw : thg)->data, n * sizeof *theta);
        gb_bench_shaft_angle(p, shaft, theta, n);
        if ((buf = malloc(n * sizeof *buf)) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            break;
        }
        gb_rng rt;
        gb_rng_seed(&rt, cfg->seed, GB_SYNTH_STREAM_TEST(index, 1 + shaft));
        rc = make_tach(cfg, theta, n, fs, shaft == 0 ? p->worm_ppr : p->gear_ppr,
                       shaft == 0 ? worm_tape : gear_tape, shaft == 0 ? worm_phase : gear_phase,
                       &rt, buf);
        if (rc != GB_OK) {
            gb_error_prefix("test '%s': %s tach: ", test, body_names[shaft]);
            break;
        }
        rc = add_tach_channel(rec, shaft == 0 ? "tach_worm" : "tach_gear", fs, buf, n,
                              shaft == 0 ? p->worm_ppr : p->gear_ppr);
        buf = NULL;
    }
    free(buf);
    free(theta);
    free(worm_tape);
    free(gear_tape);
    return rc;
}

/* The accelerometer near bearing (body, d): the bearing force through the housing, line
 * pick-up, tones (shaft orders or fixed frequencies), sensor noise, the ADC. */
static int accelerometer(const gb_synth_config *cfg, const gb_params *p, size_t index, int body, int d,
                         const gb_recording *sim, const gb_channel *thw, const gb_channel *thg,
                         gb_recording *rec)
{
    char name[32];
    snprintf(name, sizeof name, "bearing_%s_%s", body_names[body], dir_names[d]);
    gb_channel f;
    int rc = gb_recording_get(sim, name, &f);
    if (rc != GB_OK)
        return rc;
    const size_t n = thw->length;
    const double fs = thw->sample_rate;
    double *buf = malloc((n > 0 ? n : 1) * sizeof *buf);
    gb_housing *h = gb_housing_create(&cfg->housing[body][d], fs);
    if (buf == NULL || h == NULL) {
        rc = buf == NULL ? gb_error_set(GB_ENOMEM, "out of memory") : gb_error_code();
        gb_housing_destroy(h);
        free(buf);
        return rc;
    }
    rc = gb_housing_execute(h, f.data, buf, n);
    gb_housing_destroy(h);
    if (rc != GB_OK) {
        free(buf);
        return rc;
    }
    gb_rng ra;
    gb_rng_seed(&ra, cfg->seed, GB_SYNTH_STREAM_TEST(index, 3 + 3 * body + d));
    double line_phase[GB_SYNTH_LINE_HARMONICS], tone_phase[GB_SYNTH_TONES];
    for (int k = 0; k < GB_SYNTH_LINE_HARMONICS; k++)
        line_phase[k] = 2.0 * M_PI * gb_rng_uniform(&ra);
    for (size_t k = 0; k < GB_SYNTH_TONES; k++)
        tone_phase[k] = 2.0 * M_PI * gb_rng_uniform(&ra);
    for (size_t i = 0; i < n; i++) {
        double tt = (double)i / fs, a = buf[i];
        for (int k = 0; k < GB_SYNTH_LINE_HARMONICS; k++)
            if (cfg->line_amplitude[k] != 0.0)
                a += cfg->line_amplitude[k] * cos(2.0 * M_PI * cfg->line_Hz * (k + 1) * tt + line_phase[k]);
        for (size_t k = 0; k < cfg->n_tones; k++) {
            const gb_synth_tone *tn = &cfg->tones[k];
            double arg;
            if (tn->order > 0.0)
                arg = tn->order * (gb_bench_shaft_sign(p, tn->shaft) *
                                   (tn->shaft == 0 ? thw->data[i] : thg->data[i]));
            else
                arg = 2.0 * M_PI * tn->frequency_Hz * tt;
            a += tn->amplitude[body] * cos(arg + tone_phase[k]);
        }
        buf[i] = a + cfg->acc_noise * gb_rng_normal(&ra);
    }
    if ((rc = gb_adc_quantize(buf, n, cfg->acc_full_scale, cfg->adc_bits, NULL)) != GB_OK) {
        free(buf);
        return rc;
    }
    snprintf(name, sizeof name, "acc_%s_%s", body_names[body], dir_names[d]);
    return gb_recording_add_owned(rec, name, "m/s^2", fs, buf, n);
}

/* the test recording's /meta */
static int bench_meta(const gb_synth_config *cfg, const gb_synth_test *t, const gb_params *p,
                      gb_recording *rec)
{
    int rc = GB_OK;
    char text[1024];
    snprintf(text, sizeof text,
             "gearbench synthetic bench recording (generator version %d, seed %llu): the LP model "
             "of the parameter file with the deviations in true_gearbox_deviations, a motor speed "
             "ripple, zebra tapes with a butt joint and printing errors, the housing path to "
             "accelerometers near the bearings, line pick-up, bearing tones, sensor noise and a "
             "%d-bit ADC; see datasets/campaign/README.md",
             GB_SYNTH_VERSION, (unsigned long long)cfg->seed, cfg->adc_bits);
#define NUM(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, k, v)
#define STR(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, k, v)
    NUM("speed_rpm", t->worm_speed_rpm);
    NUM("torque_Nm", t->gear_torque_Nm);
    if (t->speed_profile[0] != '\0')
        STR("speed_profile", t->speed_profile);
    STR("test", t->name);
    STR("description", text);
    if (rc == GB_OK)
        rc = common_meta(rec, cfg, p);
    NUM("speed_ripple_pct", t->ripple_pct);
    NUM("speed_ripple_order", t->ripple_order);
    NUM("speed_ripple_hz", t->ripple_Hz);
    NUM("settle_s", p->settle_s);
    NUM("acc_noise_m_s2", cfg->acc_noise);
    NUM("acc_full_scale_m_s2", cfg->acc_full_scale);
    NUM("line_Hz", cfg->line_Hz);
#undef NUM
#undef STR
    return rc;
}

int gb_synth_bench_recording(const gb_synth_config *cfg, const gb_params *truth, size_t index,
                             gb_recording **out, gb_progress_fn progress, void *user)
{
    if (out != NULL)
        *out = NULL;
    if (cfg == NULL || truth == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "synth: NULL argument");
    if (check_config(cfg) != GB_OK)
        return gb_error_code();
    if (index >= cfg->n_tests)
        return gb_error_set(GB_EINVAL, "synth: test %zu of %zu", index, cfg->n_tests);
    const gb_synth_test *t = &cfg->tests[index];
    gb_rng r;
    gb_rng_seed(&r, cfg->seed, GB_SYNTH_STREAM_TEST(index, 0));
    gb_params p;
    int rc = test_params(cfg, truth, t, &r, &p);
    if (rc != GB_OK)
        return rc;
    gb_recording *sim = NULL, *rec = NULL;
    if ((rc = gb_simulate(&p, &sim, progress, user)) != GB_OK) {
        gb_error_prefix("test '%s': simulation: ", t->name);
        return rc;
    }
    gb_channel thw, thg;
    if ((rc = gb_recording_get(sim, "theta_worm", &thw)) == GB_OK &&
        (rc = gb_recording_get(sim, "theta_gear", &thg)) == GB_OK &&
        (rec = gb_recording_create()) == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK)
        rc = bench_tachs(cfg, &p, index, t->name, &thw, &thg, rec);
    for (int body = 0; body < 2 && rc == GB_OK; body++)   /* accelerometers near the bearings */
        for (int d = 0; d < 3 && rc == GB_OK; d++)
            rc = accelerometer(cfg, &p, index, body, d, sim, &thw, &thg, rec);
    if (rc == GB_OK)
        rc = bench_meta(cfg, t, &p, rec);
    gb_recording_destroy(sim);
    if (rc != GB_OK) {
        gb_recording_destroy(rec);
        return rc;
    }
    *out = rec;
    return GB_OK;
}

int gb_synth_calibration_recording(const gb_synth_config *cfg, const gb_params *truth,
                                   gb_recording **out)
{
    if (out != NULL)
        *out = NULL;
    if (cfg == NULL || truth == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "synth: NULL argument");
    if (check_config(cfg) != GB_OK || gb_params_validate(truth) != GB_OK)
        return gb_error_code();
    if (!(cfg->cal_start_rpm > 0.0 && cfg->cal_end_rpm > 0.0 && cfg->cal_duration_s > 0.0) ||
        !isfinite(cfg->cal_start_rpm + cfg->cal_end_rpm + cfg->cal_duration_s))
        return gb_error_set(GB_EINVAL, "synth: calibration %g -> %g rpm over %g s", cfg->cal_start_rpm,
                            cfg->cal_end_rpm, cfg->cal_duration_s);
    const double fs = truth->sample_rate_Hz;
    const double ns = cfg->cal_duration_s * fs;
    if (ns < 2.0 || ns > 1e9)
        return gb_error_set(GB_EINVAL, "synth: calibration of %g samples", ns);
    const size_t n = (size_t)llround(ns);
    double *worm_tape = malloc((size_t)truth->worm_ppr * sizeof *worm_tape);
    double *gear_tape = malloc((size_t)truth->gear_ppr * sizeof *gear_tape);
    double *theta = malloc(n * sizeof *theta);
    double *buf = NULL;
    gb_recording *rec = gb_recording_create();
    int rc = GB_OK;
    if (worm_tape == NULL || gear_tape == NULL || theta == NULL || rec == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    double worm_phase, gear_phase;
    if ((rc = gb_synth_tapes(cfg, truth->worm_ppr, truth->gear_ppr, worm_tape, gear_tape,
                             &worm_phase, &gear_phase)) != GB_OK)
        goto done;
    gb_rng r;
    gb_rng_seed(&r, cfg->seed, GB_SYNTH_STREAM_TEST(GB_SYNTH_MAX_TESTS, 0));
    /* unloaded: a slow linear speed drift, the shafts locked kinematically (no load, no
     * TE), from a random angle */
    const double w0 = cfg->cal_start_rpm * 2.0 * M_PI / 60.0, w1 = cfg->cal_end_rpm * 2.0 * M_PI / 60.0;
    const double acc = (w1 - w0) / cfg->cal_duration_s, theta0 = 2.0 * M_PI * gb_rng_uniform(&r);
    const double ratio = (double)truth->worm_starts / (double)truth->gear_teeth;
    for (int shaft = 0; shaft < 2; shaft++) {
        for (size_t i = 0; i < n; i++) {
            double t = (double)i / fs, th = theta0 + w0 * t + 0.5 * acc * t * t;
            theta[i] = shaft == 0 ? th : th * ratio;
        }
        buf = malloc(n * sizeof *buf);
        if (buf == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        gb_rng rt;
        gb_rng_seed(&rt, cfg->seed, GB_SYNTH_STREAM_TEST(GB_SYNTH_MAX_TESTS, 1 + shaft));
        rc = make_tach(cfg, theta, n, fs, shaft == 0 ? truth->worm_ppr : truth->gear_ppr,
                       shaft == 0 ? worm_tape : gear_tape, shaft == 0 ? worm_phase : gear_phase,
                       &rt, buf);
        if (rc != GB_OK) {
            gb_error_prefix("calibration: %s tach: ", body_names[shaft]);
            goto done;
        }
        rc = add_tach_channel(rec, shaft == 0 ? "tach_worm" : "tach_gear", fs, buf, n,
                              shaft == 0 ? truth->worm_ppr : truth->gear_ppr);
        buf = NULL;
        if (rc != GB_OK)
            goto done;
    }
    char text[512];
    snprintf(text, sizeof text,
             "gearbench synthetic tape calibration (generator version %d, seed %llu): an unloaded "
             "run, brake released, %g to %g rpm, so no transmission error and no speed fluctuation "
             "synchronous with either shaft; the same tapes and DAQ as the tests (docs/tach.md)",
             GB_SYNTH_VERSION, (unsigned long long)cfg->seed, cfg->cal_start_rpm, cfg->cal_end_rpm);
#define NUM(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, k, v)
#define STR(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, k, v)
    NUM("speed_rpm", 0.5 * (cfg->cal_start_rpm + cfg->cal_end_rpm));
    NUM("speed_start_rpm", cfg->cal_start_rpm);
    NUM("speed_end_rpm", cfg->cal_end_rpm);
    NUM("torque_Nm", 0.0);
    STR("test", GB_SYNTH_CALIBRATION);
    STR("description", text);
    if (rc == GB_OK)
        rc = common_meta(rec, cfg, truth);
#undef NUM
#undef STR
    if (rc != GB_OK)
        goto done;
    *out = rec;
    rec = NULL;
done:
    free(buf);
    free(theta);
    free(worm_tape);
    free(gear_tape);
    gb_recording_destroy(rec);
    return rc;
}

/* ---- the campaign folder --------------------------------------------------------------- */

void gb_synth_campaign_options_init(gb_synth_campaign_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->write.format = GB_FORMAT_HDF5;
    opt->write.float32 = 1;
    opt->write.deflate_level = 9;
}

/* `target` relative to the folder `from` (both made absolute); malloc'd. */
static char *relative_path(const char *from, const char *target)
{
    char a[PATH_MAX], b[PATH_MAX];
    if (realpath(from, a) == NULL || realpath(target, b) == NULL)
        return NULL;
    size_t i = 0, common = 0;
    while (a[i] != '\0' && a[i] == b[i]) {
        if (a[i] == '/')
            common = i;
        i++;
    }
    if (a[i] == '\0' && (b[i] == '/' || b[i] == '\0'))
        common = i;
    size_t ups = 0;
    for (const char *s = a + common; *s; s++)
        ups += *s == '/';
    if (a[common] == '/' && a[common + 1] == '\0')
        ups = 0;
    const char *rest = b + common + (b[common] == '/' ? 1 : 0);
    size_t len = 3 * ups + strlen(rest) + 1;
    char *out = malloc(len);
    if (out == NULL)
        return NULL;
    out[0] = '\0';
    for (size_t k = 0; k < ups; k++)
        strcat(out, "../");
    strcat(out, rest);
    return out;
}

static int file_size(const char *path, size_t *total)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return gb_error_set(GB_EIO, "cannot stat '%s': %s", path, strerror(errno));
    *total += (size_t)st.st_size;
    return GB_OK;
}

/* ---- the housing FRFs, as a tap test gives them (docs/synth.md) ---------------------- */
#define HOUSING_FRF_STEP_HZ 4.0

/* housing/acc_BODY_D.csv: the exact accelerance of the synthetic bench's path from
 * bearing_BODY_D to acc_BODY_D (gb_housing_response at the bench's sample rate: the
 * bilinear-transform modes and the 1 Hz AC coupling the recordings went through), on
 * the lines 4, 8, ... Hz up to the Nyquist frequency, without measurement error. */
static int write_housing_frfs(const gb_synth_config *cfg, const char *dir, double fs, size_t *total)
{
    char sub[PATH_MAX];
    if (snprintf(sub, sizeof sub, "%s/housing", dir) >= (int)sizeof sub)
        return gb_error_set(GB_ECANTCREAT, "path too long in '%s'", dir);
    int rc = gb_mkdir_p(sub);
    for (int body = 0; body < 2 && rc == GB_OK; body++)
        for (int d = 0; d < 3 && rc == GB_OK; d++) {
            char path[PATH_MAX];
            if (snprintf(path, sizeof path, "%s/acc_%s_%s.csv", sub, body_names[body], dir_names[d]) >=
                (int)sizeof path)
                return gb_error_set(GB_ECANTCREAT, "path too long in '%s'", dir);
            gb_housing *h = gb_housing_create(&cfg->housing[body][d], fs);
            if (h == NULL)
                return gb_error_code();
            gb_atomic_file *af = gb_atomic_open(path);
            if (af == NULL) {
                gb_housing_destroy(h);
                return gb_error_code();
            }
            FILE *f = gb_atomic_stream(af);
            const gb_housing_options *ho = &cfg->housing[body][d];
            fprintf(f, "# gearbench synth (seed %llu, generator version %d): the housing accelerance "
                    "from the model's bearing_%s_%s to acc_%s_%s, (m/s^2)/N, for e^{+j 2 pi f t}\n"
                    "# as a tap test measures it, here exact (no measurement error): m_eff %g kg, "
                    "modes %g Hz / %g kg / zeta %g and %g Hz / %g kg / zeta %g, AC coupling %g Hz, "
                    "at %g Hz sampling\n"
                    "frequency_Hz,real,imag\n",
                    (unsigned long long)cfg->seed, GB_SYNTH_VERSION, body_names[body], dir_names[d],
                    body_names[body], dir_names[d], ho->effective_mass_kg, ho->modes[0].frequency_Hz,
                    ho->modes[0].modal_mass_kg, ho->modes[0].damping_ratio, ho->modes[1].frequency_Hz,
                    ho->modes[1].modal_mass_kg, ho->modes[1].damping_ratio, ho->highpass_Hz, fs);
            size_t lines = (size_t)floor(0.5 * fs / HOUSING_FRF_STEP_HZ + 1e-9);
            for (size_t m = 1; m <= lines && rc == GB_OK; m++) {
                double fr = HOUSING_FRF_STEP_HZ * (double)m, re, im;
                rc = gb_housing_response(h, fr, &re, &im);
                if (rc == GB_OK)
                    fprintf(f, "%.10g,%.9e,%.9e\n", fr, re, im);
            }
            gb_housing_destroy(h);
            if (rc != GB_OK) {
                gb_atomic_abort(af);
                return rc;
            }
            if ((rc = gb_atomic_commit(af)) == GB_OK)
                rc = file_size(path, total);
        }
    return rc;
}

/* campaign.ini's [housing]: each pair's FRF file */
static void write_housing_section(FILE *f)
{
    fprintf(f, "\n[housing]\n"
            "; the measured path from each model bearing force to its accelerometer (a tap\n"
            "; test's accelerance, (m/s^2)/N): the model's orders go through it before check 1,\n"
            "; check 2 and the fit compare them with the bench (docs/validate.md)\n");
    for (int body = 0; body < 2; body++)
        for (int d = 0; d < 3; d++)
            fprintf(f, "acc_%s_%s = housing/acc_%s_%s.csv\n", body_names[body], dir_names[d],
                    body_names[body], dir_names[d]);
}

/* a test's motor speed ripple, as the bench's worm IAS shows it: the model of the test
 * is given it (docs/validate.md) */
static void write_test_ripple(FILE *f, const gb_synth_test *t)
{
    if (t->ripple_pct > 0.0 && t->ripple_order > 0.0 && !(t->ripple_Hz > 0.0))
        fprintf(f, "speed_ripple_pct = %.17g\nspeed_ripple_order = %.17g\n", t->ripple_pct,
                t->ripple_order);
}

static int write_campaign_ini(const gb_synth_config *cfg, const char *dir, const char *params_rel,
                              size_t *total)
{
    char path[PATH_MAX];
    if (snprintf(path, sizeof path, "%s/campaign.ini", dir) >= (int)sizeof path)
        return gb_error_set(GB_ECANTCREAT, "path too long in '%s'", dir);
    gb_atomic_file *af = gb_atomic_open(path);
    if (af == NULL)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    fprintf(f,
            "; The shipped bench campaign: a synthetic test bench, regenerated bit for bit by\n"
            ";   gearbench synth --seed %llu -o DIR        (generator version %d)\n"
            "; The \"bench\" is the LP model of `params` with a few documented deviations (the\n"
            "; true gearbox) plus what a real bench adds: motor speed ripple, zebra tapes with a\n"
            "; butt joint and printing errors, the housing path to accelerometers near the\n"
            "; bearings, line pick-up, bearing tones, sensor noise and a 24-bit ADC. The numbers\n"
            "; are in README.md beside this file and in each recording's /meta.\n"
            "\n[campaign]\n"
            "name = synthetic-bench\n"
            "description = gearbench synthetic bench (seed %llu): paper Table 4, 3 speeds x 3 "
            "torques, 25/215 ppr tapes, triaxial accelerometers near the bearings, 25.6 kHz\n"
            "params = %s\n"
            "tach_worm = tach_worm\n"
            "tach_gear = tach_gear\n"
            "; an unloaded run (1200 rpm) with the same tapes, worm and gear: the tapes'\n"
            "; geometry for the TE must come from a calibration, not from the test itself\n"
            "; (docs/tach.md; the mesh order is synchronous with both shafts)\n"
            "tape_calibration = %s.h5\n"
            "; check 3: the mains pick-up (50 Hz and harmonics) crosses the mesh orders during\n"
            "; the run-up (order 2 at 1500 rpm); the speeds where it meets a cut are left out\n"
            "line_frequency_hz = 50\n"
            "\n[tolerances]\n"
            "; check 1 on the TE: the tapes' residual after calibration and the motor\n"
            "; ripple (0.15 %% at 2100 rpm, 4 N m) keep the bench TE within these\n"
            "te_correlation_min = 0.8\n"
            "te_nrmse_max = 0.2\n"
            "te_magnitude_ratio_max = 2\n"
            "; accelerations against bearing forces: the housing path and the bench's other\n"
            "; sources (line pick-up on order 5 at 1200 rpm, the ripple's order 2) shape them\n"
            "; differently, so their TSA shapes are reported, not judged\n"
            "channel_correlation_min = none\n"
            "channel_nrmse_max = none\n"
            "; check 2: normalised Index_TSA series over speed and torque\n"
            "trend_agreement_min = 0.5\n"
            "normalized_difference_max = 0.4\n"
            "; check 3 on the run-up: order cuts over speed, each over its median\n"
            "runup_correlation_min = 0.9\n"
            "runup_peak_speed_max = 0.05\n"
            "runup_peak_ratio_max = 2\n"
            "\n[pairs]\n",
            (unsigned long long)cfg->seed, GB_SYNTH_VERSION, (unsigned long long)cfg->seed,
            params_rel, GB_SYNTH_CALIBRATION);
    for (int body = 0; body < 2; body++)
        for (int d = 0; d < 3; d++)
            fprintf(f, "acc_%s_%s = bearing_%s_%s\n", body_names[body], dir_names[d],
                    body_names[body], dir_names[d]);
    write_housing_section(f);
    for (size_t i = 0; i < cfg->n_tests; i++) {
        const gb_synth_test *t = &cfg->tests[i];
        double v0 = 0.0, v1 = 0.0, secs = 0.0;
        if (t->speed_profile[0] != '\0' &&   /* check 3: the law comes from the worm tach */
            sscanf(t->speed_profile, "ramp:%lf:%lf:%lf", &v0, &v1, &secs) == 3)
            fprintf(f, "\n; a run-up, %g -> %g rpm in %g s: check 3 compares the order cuts of the\n"
                    "; mesh order and its second multiple; the model runs the ramp fitted to the\n"
                    "; worm tach\n[test %s]\nrecording = bench/%s.h5\nkind = runup\n"
                    "gear_torque_Nm = %.17g\n", v0, v1, secs, t->name, t->name, t->gear_torque_Nm);
        else {
            fprintf(f, "\n[test %s]\nrecording = bench/%s.h5\nworm_speed_rpm = %.17g\ngear_torque_Nm = %.17g\n",
                    t->name, t->name, t->worm_speed_rpm, t->gear_torque_Nm);
            write_test_ripple(f, t);
        }
    }
    int rc = gb_atomic_commit(af);
    if (rc == GB_OK)
        rc = file_size(path, total);
    return rc;
}

int gb_synth_campaign(const gb_synth_config *cfg, const gb_synth_campaign_options *opt,
                      const char *dir, size_t *bytes)
{
    if (bytes != NULL)
        *bytes = 0;
    if (cfg == NULL || opt == NULL || dir == NULL || dir[0] == '\0')
        return gb_error_set(GB_EINVAL, "synth: NULL argument");
    if (check_config(cfg) != GB_OK)
        return gb_error_code();
    /* which recordings */
    int want[GB_SYNTH_MAX_TESTS + 1] = {0};
    if (opt->tests == NULL) {
        for (size_t i = 0; i <= cfg->n_tests; i++)
            want[i] = 1;
    } else {
        if (opt->n_tests == 0)
            return gb_error_set(GB_EINVAL, "synth: an empty test selection");
        for (size_t k = 0; k < opt->n_tests; k++) {
            const char *name = opt->tests[k];
            size_t idx = SIZE_MAX;
            if (strcmp(name, GB_SYNTH_CALIBRATION) == 0)
                idx = cfg->n_tests;
            for (size_t i = 0; i < cfg->n_tests && idx == SIZE_MAX; i++)
                if (strcmp(name, cfg->tests[i].name) == 0)
                    idx = i;
            if (idx == SIZE_MAX) {
                char list[1024] = "";
                size_t len = 0;
                for (size_t i = 0; i < cfg->n_tests; i++)
                    len += (size_t)snprintf(list + len, sizeof list - len, "%s, ", cfg->tests[i].name);
                snprintf(list + len, sizeof list - len, "%s", GB_SYNTH_CALIBRATION);
                return gb_error_set(GB_ENOTFOUND, "unknown test '%s' (the campaign has %s)", name, list);
            }
            if (want[idx])
                return gb_error_set(GB_EINVAL, "test '%s' is selected twice", name);
            want[idx] = 1;
        }
    }

    char params_path[GB_PATH_MAX];
    int rc;
    if (opt->params_path != NULL) {
        if (strlen(opt->params_path) >= sizeof params_path)
            return gb_error_set(GB_EINVAL, "synth: parameter path too long");
        strcpy(params_path, opt->params_path);
    } else if ((rc = gb_params_default_path(params_path, sizeof params_path)) != GB_OK) {
        return rc;
    }
    gb_params model, truth;
    gb_params_init(&model);
    if ((rc = gb_params_load(&model, params_path)) != GB_OK)
        return rc;
    if ((rc = gb_params_validate(&model)) != GB_OK)
        return gb_error_prefix("%s: ", params_path);
    if ((rc = gb_synth_truth(cfg, &model, &truth)) != GB_OK)
        return rc;
    for (size_t i = 0; i < opt->n_sets; i++)
        if ((rc = gb_params_set(&truth, opt->sets[i])) != GB_OK)
            return rc;
    if ((rc = gb_params_validate(&truth)) != GB_OK)
        return gb_error_prefix("the true gearbox: ");

    /* the campaign is built beside DIR and swapped in at the end (docs/robustness.md) */
    gb_output_dir *od = gb_output_dir_begin(dir);
    if (od == NULL)
        return gb_error_code();
    const char *w = gb_output_dir_temp(od);
    char sub[PATH_MAX];
    char *rel = NULL;
    if (snprintf(sub, sizeof sub, "%s/bench", w) >= (int)sizeof sub)
        rc = gb_error_set(GB_ECANTCREAT, "path too long in '%s'", dir);
    else
        rc = gb_mkdir_p(sub);
    /* the temporary folder is DIR's sibling: the same relative path holds from DIR */
    if (rc == GB_OK && (rel = relative_path(w, params_path)) == NULL)
        rc = gb_error_set(GB_ECANTCREAT, "cannot resolve '%s' against '%s': %s", params_path, dir,
                          strerror(errno));
    size_t total = 0, n_files = 0, done = 0;
    for (size_t i = 0; i <= cfg->n_tests; i++)
        n_files += (size_t)want[i];
    for (size_t i = 0; i <= cfg->n_tests && rc == GB_OK; i++) {
        if (!want[i])
            continue;
        gb_recording *rec = NULL;
        char path[PATH_MAX];
        int len;
        if (i < cfg->n_tests)
            len = snprintf(path, sizeof path, "%s/%s.h5", sub, cfg->tests[i].name);
        else
            len = snprintf(path, sizeof path, "%s/%s.h5", w, GB_SYNTH_CALIBRATION);
        if (len < 0 || (size_t)len >= sizeof path) {
            rc = gb_error_set(GB_ECANTCREAT, "path too long in '%s'", dir);
            break;
        }
        if (i < cfg->n_tests)
            rc = gb_synth_bench_recording(cfg, &truth, i, &rec, NULL, NULL);
        else
            rc = gb_synth_calibration_recording(cfg, &truth, &rec);
        if (rc == GB_OK)
            rc = gb_recording_write(rec, path, &opt->write);
        if (rc == GB_OK)
            rc = file_size(path, &total);
        gb_recording_destroy(rec);
        done++;
        if (rc == GB_OK && opt->progress != NULL &&
            opt->progress((double)done / (double)(n_files + 1), opt->progress_user))
            rc = gb_error_set(GB_ECANCELLED, "cancelled");
    }
    if (rc == GB_OK)
        rc = write_campaign_ini(cfg, w, rel, &total);
    if (rc == GB_OK)
        rc = write_housing_frfs(cfg, w, truth.sample_rate_Hz, &total);
    free(rel);
    if (rc == GB_OK)
        rc = gb_output_dir_commit(od);
    else
        gb_output_dir_abort(od);
    if (rc == GB_OK && opt->progress != NULL)
        opt->progress(1.0, opt->progress_user);
    if (rc == GB_OK && bytes != NULL)
        *bytes = total;
    return rc;
}
