/* The housing path of a campaign (docs/validate.md, "The housing path: [housing]"):
 * - the FRF reader and its interpolation against closed forms (a response linear in f is
 *   reproduced exactly between lines; a first-order high-pass within the bound of linear
 *   interpolation, h^2/8 max|H''|; magnitude/phase columns give what real/imag give);
 * - the reader's refusals, each GB_ECONFIG naming the line;
 * - a known answer: a "bench" that is the model's simulation with each bearing force put
 *   through a housing (gb_housing: a mass line, a resonance among the low orders and an
 *   AC coupling, applied in the time domain at the recording's rate) and an FRF file of
 *   that housing's exact response: check 1 through the FRF gives correlation ~1 and a
 *   magnitude ratio ~1, check 2's indices agree; the same campaign without [housing]
 *   correlates clearly less. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "model_fixtures.h"

#include "gearbench/bench.h"
#include "gearbench/error.h"
#include "gearbench/fit.h"
#include "gearbench/synth.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char *tmp;

/* ---- the reader and its interpolation ----------------------------------------------------- */

static gb_housing_frf *parse(const char *text)
{
    return gb_housing_frf_parse(text, strlen(text), "frf.csv");
}

static void test_linear_is_exact(void **state)
{
    (void)state;
    /* H(f) = (2 - 0.01 f) + j (0.5 + 0.003 f) on unevenly spaced lines */
    static const double lines[] = {10, 13, 20, 41, 100, 250, 251, 400};
    char text[4096];
    size_t off = (size_t)snprintf(text, sizeof text, "# a comment\n\nfrequency_Hz,real,imag\n");
    for (size_t i = 0; i < sizeof lines / sizeof lines[0]; i++)
        off += (size_t)snprintf(text + off, sizeof text - off, "%.17g, %.17g ,%.17g\r\n", lines[i],
                                2 - 0.01 * lines[i], 0.5 + 0.003 * lines[i]);
    gb_housing_frf *h = parse(text);
    if (h == NULL)
        fail_msg("%s", gb_error_message());
    double lo, hi;
    assert_int_equal(gb_housing_frf_lines(h, &lo, &hi), 8);
    assert_true(lo == 10 && hi == 400);
    for (double f = 10; f <= 400; f += 0.731) {
        double re, im;
        assert_int_equal(gb_housing_frf_eval(h, f, &re, &im), GB_OK);
        assert_close(re, 2 - 0.01 * f, 1e-13, 0);
        assert_close(im, 0.5 + 0.003 * f, 1e-13, 0);
    }
    double re, im;
    assert_int_equal(gb_housing_frf_eval(h, 400, &re, &im), GB_OK);
    assert_true(re == 2 - 0.01 * 400);
    assert_int_equal(gb_housing_frf_eval(h, 9.999, &re, &im), GB_EINVAL);
    assert_int_equal(gb_housing_frf_eval(h, 400.001, &re, &im), GB_EINVAL);
    assert_int_equal(gb_housing_frf_eval(h, NAN, &re, &im), GB_EINVAL);
    gb_housing_frf_destroy(h);
    gb_housing_frf_destroy(NULL);
}

/* H(f) = j f / (fc + j f), lines every d Hz: linear interpolation of the real and the
 * imaginary part errs by at most d^2/8 max|H''| (each part separately) */
static void test_highpass_within_bound(void **state)
{
    (void)state;
    const double fc = 50, d = 5;
    size_t cap = 1 << 20, off = 0;
    char *ri = malloc(cap), *mp = malloc(cap), *mr = malloc(cap);
    assert_true(ri && mp && mr);
    off = (size_t)snprintf(ri, cap, "frequency_Hz,real,imag\n");
    size_t o2 = (size_t)snprintf(mp, cap, "Frequency_Hz,Magnitude,Phase_deg\n");
    size_t o3 = (size_t)snprintf(mr, cap, "freq_hz,mag,phase_rad\n");
    for (double f = 5; f <= 2000; f += d) {
        double den = fc * fc + f * f, re = f * f / den, im = f * fc / den;
        off += (size_t)snprintf(ri + off, cap - off, "%.17g,%.17g,%.17g\n", f, re, im);
        o2 += (size_t)snprintf(mp + o2, cap - o2, "%.17g,%.17g,%.17g\n", f, hypot(re, im),
                               atan2(im, re) * 180 / M_PI);
        o3 += (size_t)snprintf(mr + o3, cap - o3, "%.17g,%.17g,%.17g\n", f, hypot(re, im), atan2(im, re));
    }
    gb_housing_frf *a = parse(ri), *b = parse(mp), *c = parse(mr);
    if (a == NULL || b == NULL || c == NULL)
        fail_msg("%s", gb_error_message());
    /* |H''| of each part is at most 2 / fc^2 (at f near fc; numerically 1.5 / fc^2) */
    const double bound = d * d / 8 * 2 / (fc * fc);
    double worst = 0;
    for (double f = 5; f <= 2000; f += 0.37) {
        double den = fc * fc + f * f, re0 = f * f / den, im0 = f * fc / den, re, im, re2, im2, re3, im3;
        assert_int_equal(gb_housing_frf_eval(a, f, &re, &im), GB_OK);
        assert_int_equal(gb_housing_frf_eval(b, f, &re2, &im2), GB_OK);
        assert_int_equal(gb_housing_frf_eval(c, f, &re3, &im3), GB_OK);
        worst = fmax(worst, fmax(fabs(re - re0), fabs(im - im0)));
        assert_true(fabs(re - re0) <= bound && fabs(im - im0) <= bound);
        /* the same lines, in polar form */
        assert_close(re2, re, 1e-12, 0);
        assert_close(im2, im, 1e-12, 0);
        assert_close(re3, re, 1e-12, 0);
        assert_close(im3, im, 1e-12, 0);
    }
    /* the bound is not loose by orders of magnitude: the interpolation is linear */
    assert_true(worst > 0.1 * bound);
    gb_housing_frf_destroy(a);
    gb_housing_frf_destroy(b);
    gb_housing_frf_destroy(c);
    free(ri);
    free(mp);
    free(mr);
}

static void refused(const char *text, const char *needle)
{
    gb_housing_frf *h = parse(text);
    if (h != NULL)
        fail_msg("accepted: %s", text);
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    if (strstr(gb_error_message(), needle) == NULL)
        fail_msg("message '%s' lacks '%s'", gb_error_message(), needle);
}

static void test_refusals(void **state)
{
    (void)state;
    refused("frequency_Hz,real,imag\n10,1,0\n10,1,0\n", "frf.csv:3: frequency 10 Hz is not above");
    refused("frequency_Hz,real,imag\n10,1,0\n5,1,0\n", "frf.csv:3:");
    refused("frequency_Hz,real,imag\n10,1,0\n20,nan,0\n", "frf.csv:3: field 2 'nan' is not a finite");
    refused("frequency_Hz,real,imag\n10,1,0\n20,1,inf\n", "frf.csv:3: field 3");
    refused("frequency_Hz,real,imag\n10,1,0\n20,1e999,0\n", "frf.csv:3: field 2");
    refused("frequency_Hz,real,imag\n10,1,0\n20,1\n", "frf.csv:3: 2 field(s)");
    refused("frequency_Hz,real,imag\n10,1,0\n20,1,0,4\n", "frf.csv:3: 4 field(s)");
    refused("frequency_Hz,real,imag\n10,1,0\n20,1x,0\n", "frf.csv:3: field 2 '1x'");
    refused("frequency_Hz,real,imag\n-1,1,0\n20,1,0\n", "frf.csv:2: frequency -1 Hz is negative");
    refused("frequency_Hz,magnitude,phase_deg\n10,-1,0\n20,1,0\n", "frf.csv:2: magnitude -1");
    refused("frequency_Hz,magnitude,phase\n10,1,0\n20,1,0\n", "phase_deg or phase_rad");
    refused("time_s,real,imag\n10,1,0\n20,1,0\n", "frf.csv:1: expected the header");
    refused("frequency_Hz,real\n10,1\n20,1\n", "frf.csv:1: expected the header");
    refused("frequency_Hz,volts,imag\n10,1,0\n20,1,0\n", "frf.csv:1: columns 'volts,imag'");
    refused("frequency_Hz,real,imag\n10,1,0\n", "1 frequency line(s)");
    refused("# nothing\n", "no header");
    refused("", "no header");
    const char nul[] = "frequency_Hz,real,imag\n10,1,0\n2\0,1,0\n";
    assert_null(gb_housing_frf_parse(nul, sizeof nul - 1, "frf.csv"));
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "frf.csv:3: not a text file"));
    assert_null(gb_housing_frf_load(gb_test_path(tmp, "nowhere.csv")));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
}

/* ---- the known answer: model-as-bench through a known housing ------------------------------- */
enum { S = 512 };
static const double RPM[2] = {2400, 2400}, TORQUE[2] = {4, 12}, FS = 12800.0;
static const char *const NAMES[2] = {"2400rpm_4Nm", "2400rpm_12Nm"};
static const char *const BENCH_CH[3] = {"acc_worm_y", "acc_gear_y", "acc_worm_z"};
static const char *const MODEL_CH[3] = {"bearing_worm_y", "bearing_gear_y", "bearing_worm_z"};

/* a housing that reshapes the first orders: mass line 1 kg, a mode at 95 Hz (between
 * orders 2 and 3 at 2400 rpm), AC coupling at 30 Hz */
static void housing_options(gb_housing_options *h)
{
    memset(h, 0, sizeof *h);
    h->effective_mass_kg = 1.0;
    h->n_modes = 1;
    h->modes[0] = (gb_housing_mode){95.0, 0.05, 0.2};
    h->highpass_Hz = 30.0;
}

/* a mesh stiffness that varies over the pitch (orders 1 and 2 and their harmonics) */


/* the exact response of the digital housing on 1 Hz lines up to the Nyquist frequency */
static void write_frf(const char *path)
{
    gb_housing_options ho;
    housing_options(&ho);
    gb_housing *h = gb_housing_create(&ho, FS);
    assert_non_null(h);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "frequency_Hz,real,imag\n");
    for (int k = 1; k <= (int)(FS / 2); k++) {
        double re, im;
        assert_int_equal(gb_housing_response(h, k, &re, &im), GB_OK);
        fprintf(f, "%d,%.17g,%.17g\n", k, re, im);
    }
    fclose(f);
    gb_housing_destroy(h);
}

static void write_bench(const gb_recording *sim, const char *path)
{
    gb_recording *b = gb_recording_create();
    assert_non_null(b);
    gb_channel ch;
    for (int t = 0; t < 2; t++) {
        const char *name = t ? "tach_gear" : "tach_worm";
        assert_int_equal(gb_recording_get(sim, name, &ch), GB_OK);
        assert_int_equal(gb_recording_add(b, name, "V", ch.sample_rate, ch.data, ch.length), GB_OK);
        assert_int_equal(gb_recording_set_ppr(b, (size_t)t, ch.ppr), GB_OK);
    }
    gb_housing_options ho;
    housing_options(&ho);
    for (int k = 0; k < 3; k++) {
        assert_int_equal(gb_recording_get(sim, MODEL_CH[k], &ch), GB_OK);
        double *y = malloc(ch.length * sizeof *y);
        gb_housing *h = gb_housing_create(&ho, ch.sample_rate);
        assert_true(y != NULL && h != NULL);
        assert_int_equal(gb_housing_execute(h, ch.data, y, ch.length), GB_OK);
        gb_housing_destroy(h);
        assert_int_equal(gb_recording_add_owned(b, BENCH_CH[k], "m/s^2", ch.sample_rate, y, ch.length),
                         GB_OK);
    }
    assert_int_equal(gb_recording_write(b, path, NULL), GB_OK);
    gb_recording_destroy(b);
}

static const char *write_campaign(const char *name, const char *housing)
{
    static char path[4200];
    snprintf(path, sizeof path, "%s/%s.ini", tmp, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "[campaign]\nname = %s\nparams = params.ini\nsamples_per_rev = %d\n[tolerances]\n"
            "channel_magnitude_ratio_max = 1.05\n[pairs]\n", name, S);
    for (int k = 0; k < 3; k++)
        fprintf(f, "%s = %s\n", BENCH_CH[k], MODEL_CH[k]);
    if (housing != NULL)
        fputs(housing, f);
    for (int i = 0; i < 2; i++)
        fprintf(f, "[test %s]\nrecording = %s.h5\nworm_speed_rpm = %g\ngear_torque_Nm = %g\n"
                "from_s = 0.25\n", NAMES[i], NAMES[i], RPM[i], TORQUE[i]);
    fclose(f);
    return path;
}

static int setup(void **state)
{
    (void)state;
    tmp = gb_test_tmpdir();
    if (tmp == NULL)
        return -1;
    gb_params base;
    gb_params_init(&base);
    char def[4096];
    if (gb_params_default_path(def, sizeof def) != GB_OK || gb_params_load(&base, def) != GB_OK)
        return -1;
    gb_test_write_validation_surface(gb_test_path(tmp, "surface.csv"));
    snprintf(base.mesh_surface, sizeof base.mesh_surface, "%s", gb_test_path(tmp, "surface.csv"));
    base.mesh_constant_N_per_m = 0;
    base.sample_rate_Hz = FS;
    base.settle_s = 0.1;
    base.duration_s = 0.5;   /* lengthened by the validation to cover a gear revolution */
    gb_test_write_params(&base, gb_test_path(tmp, "params.ini"));
    write_frf(gb_test_path(tmp, "frf.csv"));
    for (int i = 0; i < 2; i++) {
        gb_params p = base;
        p.worm_speed_rad_s = RPM[i] * 2 * M_PI / 60;
        p.gear_torque_Nm = TORQUE[i];
        p.settle_s = 0.137;   /* another start phase than the validation's simulation */
        p.duration_s = 1.3;
        gb_recording *r = NULL;
        if (gb_simulate(&p, &r, NULL, NULL) != GB_OK)
            fail_msg("simulate: %s", gb_error_message());
        char path[4200];
        snprintf(path, sizeof path, "%s/%s.h5", tmp, NAMES[i]);
        write_bench(r, path);
        gb_recording_destroy(r);
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static gb_validation *run(const char *path, gb_campaign **c)
{
    *c = gb_campaign_load(path);
    if (*c == NULL)
        fail_msg("%s", gb_error_message());
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    opt.jobs = 2;
    gb_validation *v = gb_validate_run(*c, &opt);
    if (v == NULL)
        fail_msg("validate: %s", gb_error_message());
    return v;
}

static void test_model_through_known_housing(void **state)
{
    (void)state;
    gb_campaign *cw, *co;
    gb_validation *with = run(write_campaign("with", "[housing]\nacc_worm_y = frf.csv\n"
                                             "acc_gear_y = frf.csv\nacc_worm_z = frf.csv\n"), &cw);
    gb_validation *without = run(write_campaign("without", NULL), &co);
    assert_non_null(cw->pairs[0].frf);
    assert_null(co->pairs[0].frf);
    for (size_t i = 0; i < 2; i++) {
        const gb_test_result *tw = &with->tests[i], *to = &without->tests[i];
        for (size_t k = 0; k < 3; k++) {
            const gb_pair_result *pw = &tw->pairs[k], *po = &to->pairs[k];
            print_message("%s %s: with the FRF corr %.6f ratio %.5f index %.4g / %.4g (orders 1..%zu); "
                          "without corr %.4f\n", NAMES[i], BENCH_CH[k], pw->shape.correlation,
                          pw->magnitude_ratio, pw->index_exp, pw->index_num, pw->housing_orders,
                          po->shape.correlation);
            /* the same signal path on both sides: what remains is the simulations' start
             * phase (a shift of whole samples aligns them: correlation 0.99997) and the
             * time-domain filter's start transient (its slowest pole, the 95 Hz mode,
             * decays with 33 ms: e^-7 by from_s = 0.25 s) */
            assert_true(pw->shape.correlation > 0.9999);
            assert_close(pw->magnitude_ratio, 1.0, 1e-3, 0);
            assert_int_equal(pw->magnitude_pass, 1);
            assert_close(pw->index_exp, pw->index_num, 0, 1e-3);
            /* 6400 Hz Nyquist over 40 Hz orders */
            assert_int_equal(pw->housing_orders, 160);
            assert_true(pw->bench_rate_Hz == FS);
            /* without it: the resonance and the AC coupling reshape the first orders */
            assert_true(po->shape.correlation < pw->shape.correlation - 0.05);
            assert_true(isnan(po->magnitude_ratio));
            assert_int_equal(po->magnitude_pass, -1);
            assert_int_equal(po->housing_orders, 0);
        }
        /* the TE does not go through a housing */
        assert_true(tw->te.correlation == to->te.correlation);
    }
    /* the magnitude checks are counted: 3 pairs x 2 tests more */
    assert_int_equal(with->checks, without->checks + 6);
    gb_validation_destroy(with);
    gb_validation_destroy(without);
    gb_campaign_destroy(cw);
    gb_campaign_destroy(co);
}

/* an FRF that stops short of the orders compared: refused naming the frequency */
static void test_frf_too_short(void **state)
{
    (void)state;
    FILE *f = fopen(gb_test_path(tmp, "short.csv"), "w");
    assert_non_null(f);
    fprintf(f, "frequency_Hz,real,imag\n10,1,0\n5000,1,0\n");
    fclose(f);
    gb_campaign *c = gb_campaign_load(write_campaign("short", "[housing]\nacc_gear_y = short.csv\n"));
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    assert_null(gb_validate_run(c, &opt));
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    const char *m = gb_error_message();
    if (strstr(m, "short.ini:12: [housing] 'acc_gear_y': test '2400rpm_4Nm' compares orders 1..160") == NULL ||
        strstr(m, "6400 Hz is outside it") == NULL)
        fail_msg("%s", m);
    gb_campaign_destroy(c);
}

/* The fit's shape term through the FRF (docs/fit.md): at the bench's own parameters a
 * bench that is the model through a known housing is reproduced to far below its noise
 * floor (1e-3 of each TSA's rms) with the FRF, and is not without it; line_Hz leaves the
 * orders on a line harmonic out of the dof (at 40 Hz worm speed, 50 Hz lines fall on
 * orders 5, 10, ... 40: 8 orders x 2 tests x 3 pairs x re/im) */
static gb_fit_result *fit(const char *campaign, double line_Hz)
{
    gb_campaign *c = gb_campaign_load(campaign);
    if (c == NULL)
        fail_msg("%s", gb_error_message());
    gb_fit_free fr;
    assert_int_equal(gb_fit_free_parse("friction.mu", &fr), GB_OK);
    gb_fit_options o;
    gb_fit_options_init(&o);
    o.max_iter = 1;
    o.jobs = 2;
    o.use_te = o.use_trends = 0;
    o.line_Hz = line_Hz;
    gb_fit_result *r = NULL;
    if (gb_fit_run(c, &fr, 1, &o, &r) != GB_OK)
        fail_msg("fit: %s", gb_error_message());
    gb_campaign_destroy(c);
    return r;
}

static void test_fit_through_housing(void **state)
{
    (void)state;
    const char *housing = "[housing]\nacc_worm_y = frf.csv\nacc_gear_y = frf.csv\nacc_worm_z = frf.csv\n";
    gb_fit_result *with = fit(write_campaign("fit_with", housing), 0);
    gb_fit_result *line = fit(write_campaign("fit_line", housing), 50);
    gb_fit_result *without = fit(write_campaign("fit_without", NULL), 0);
    print_message("reduced chi2 at the truth: %.3g through the FRF, %.3g with the line orders out, "
                  "%.3g without the FRF\n", with->chi2_start / (double)with->dof,
                  line->chi2_start / (double)line->dof, without->chi2_start / (double)without->dof);
    assert_true(with->chi2_start / (double)with->dof < 1);   /* measured 0.14 */
    assert_true(without->chi2_start / (double)without->dof > 100);
    assert_int_equal(line->n_residuals, with->n_residuals);
    assert_int_equal(line->dof, with->dof - 96);
    assert_true(line->chi2_start <= with->chi2_start);
    gb_fit_result_destroy(with);
    gb_fit_result_destroy(line);
    gb_fit_result_destroy(without);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_is_exact),
        cmocka_unit_test(test_highpass_within_bound),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_model_through_known_housing),
        cmocka_unit_test(test_frf_too_short),
        cmocka_unit_test(test_fit_through_housing),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
