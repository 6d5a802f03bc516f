/* Order maps (docs/orders.md) against known answers: on arrays, tones on the order grid
 * come out at their peak amplitude and their Hann neighbours at half of it, the mean at
 * order 0, a tone on the frequency grid likewise; frames and bins as documented; bad
 * options and data refused. Over a recording, a synthesised 600 -> 3000 rpm run-up at
 * 25.6 kHz (1 ppr tach from gb_pulse_synthesize) whose channel holds orders 1 and 12 of
 * constant amplitude, the fractional order 3.57 and order 8 through an SDOF resonance
 * (the closed-form FRF H(r) = 1 / (1 - r^2 + 2 i zeta r), r = 8 f_shaft / f_n, applied
 * to the order): the amplitudes within 1 % away from the resonance, the resonance speed
 * within 0.5 % of 60 f_n sqrt(1 - 2 zeta^2) / 8; the frequency map puts order 12 at
 * 12 rpm / 60 Hz; one thread and two give the same bits. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/ordermap.h"
#include "gearbench/ordermap_run.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FS 25600.0
#define DUR 20.0
#define RPM0 600.0
#define RPM1 3000.0
#define FN 240.0      /* Hz */
#define ZETA 0.03
#define K_RES 8.0

static double theta_runup(double t)
{
    const double f0 = RPM0 / 60.0, f1 = RPM1 / 60.0;
    return 0.2 + 2.0 * M_PI * (f0 * t + 0.5 * (f1 - f0) / DUR * t * t);
}

static double complex frf(double rpm)
{
    double r = K_RES * rpm / 60.0 / FN;
    return 1.0 / (1.0 - r * r + 2.0 * I * ZETA * r);
}

/* the map with each frame's speed from the angle samples' times t[R S]: its mean over
 * the frame's span */
static gb_ordermap *create_from_times(const gb_ordermap_options *o, size_t R, const double *t)
{
    size_t hop = 0, nf = gb_ordermap_frame_count(o, R, &hop);
    const size_t N = o->window_revs * o->samples_per_rev;
    double *rpm = malloc((nf > 0 ? nf : 1) * sizeof *rpm);
    assert_non_null(rpm);
    for (size_t f = 0; f < nf; f++)
        rpm[f] = 60.0 * (double)(N - 1) / (double)o->samples_per_rev / (t[f * hop + N - 1] - t[f * hop]);
    gb_ordermap *m = gb_ordermap_create(o, R, rpm, nf);
    free(rpm);
    return m;
}

/* ---- arrays --------------------------------------------------------------------- */
static void test_array_known_orders(void **state)
{
    const size_t S = 64, R = 40, W = 4;
    double *t = malloc(R * S * sizeof *t), *y = malloc(R * S * sizeof *y);
    assert_non_null(t);
    assert_non_null(y);
    for (size_t i = 0; i < R * S; i++) {
        double th = 2.0 * M_PI * (double)i / (double)S;
        t[i] = (double)i / (S * 20.0) + 1e-4 * sin(0.1 * (double)i / S);   /* about 1200 rpm */
        y[i] = 0.2 + 1.0 * cos(3.0 * th + 0.2) + 0.5 * cos(7.25 * th - 1.0) + 0.25 * cos(20.5 * th);
    }
    gb_ordermap_options o;
    gb_ordermap_options_init(&o);
    o.samples_per_rev = S;
    o.window_revs = W;
    o.orders_max = 25.0;
    o.rpm_step = 1000.0;   /* one bin: every frame */
    gb_ordermap *m = create_from_times(&o, R, t);
    assert_non_null(m);
    size_t nl, nb, nf, flen, hop;
    const double *axis, *rpm, *frpm;
    const size_t *frames;
    double step;
    gb_ordermap_axis(m, &nl, &axis);
    gb_ordermap_bins(m, &nb, &rpm, &frames, &step);
    gb_ordermap_frames(m, &nf, &frpm, &flen, &hop);
    assert_int_equal(nl, 101);              /* 0 .. 25 in steps of 1/4 */
    assert_close(axis[29], 7.25, 0.0, 1e-15);
    assert_int_equal(flen, W * S);
    assert_int_equal(hop, W * S / 2);
    assert_int_equal(nf, (R * S - W * S) / hop + 1);
    assert_int_equal(nb, 1);
    assert_int_equal(frames[0], nf);
    assert_close(rpm[0], 1000.0, 0.0, 0.0);
    assert_close(frpm[0], 1200.0, 0.0, 1e-3);
    gb_ordermap_work *w = gb_ordermap_work_create(m);
    assert_non_null(w);
    double *a = malloc(nb * nl * sizeof *a);
    assert_non_null(a);
    assert_int_equal(gb_ordermap_execute(m, w, y, a), GB_OK);
    assert_close(a[0], 0.2, 1e-12, 0.0);
    /* the line next to order 0 holds nothing: each frame's mean is removed before the
     * window, so the constant 0.2 does not leak into order 1/W (0.1 here if it did) */
    assert_close(a[1], 0.0, 1e-12, 0.0);
    assert_close(a[2], 0.0, 1e-12, 0.0);
    assert_close(a[12], 1.0, 1e-12, 0.0);     /* order 3 */
    assert_close(a[11], 0.5, 1e-12, 0.0);     /* Hann: half at the neighbouring lines */
    assert_close(a[13], 0.5, 1e-12, 0.0);
    assert_close(a[29], 0.5, 1e-12, 0.0);     /* order 7.25 */
    assert_close(a[82], 0.25, 1e-12, 0.0);    /* order 20.5 */
    assert_close(a[50], 0.0, 1e-12, 0.0);
    /* frame by frame: the bin's power average of gb_ordermap_execute_frames is the map */
    double *pw = malloc(nf * nl * sizeof *pw);
    assert_non_null(pw);
    assert_int_equal(gb_ordermap_execute_frames(m, w, y + 2 * hop, 2, nf - 2, pw + 2 * nl), GB_OK);
    assert_int_equal(gb_ordermap_execute_frames(m, w, y, 0, 2, pw), GB_OK);
    for (size_t j = 0; j < nl; j++) {
        double sum = 0.0;
        for (size_t f = 0; f < nf; f++)
            sum += pw[f * nl + j];
        assert_close(sqrt(sum / (double)nf), a[j], 1e-15, 1e-12);
    }
    assert_int_equal(gb_ordermap_frame_bins(m)[nf - 1], 0);
    assert_int_equal(gb_ordermap_execute_frames(m, w, y, 1, nf, pw), GB_EINVAL);   /* beyond the frames */
    free(pw);
    /* NaN refused, naming the sample */
    y[77] = NAN;
    assert_int_equal(gb_ordermap_execute(m, w, y, a), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "sample 77"));
    /* a work object of another map */
    gb_ordermap *m2 = create_from_times(&o, R, t);
    assert_non_null(m2);
    assert_int_equal(gb_ordermap_execute(m2, w, y, a), GB_EINVAL);
    gb_ordermap_destroy(m2);
    gb_ordermap_work_destroy(w);
    gb_ordermap_destroy(m);
    free(a);
    free(t);
    free(y);
}

static void test_array_bins_and_power_average(void **state)
{
    /* two speeds: the first 20 revolutions at 600 rpm, the next 20 at 1800; amplitude
     * 1 then 2 of order 5; frames straddling the change average in a middle bin */
    const size_t S = 32, R = 40;
    double *t = malloc(R * S * sizeof *t), *y = malloc(R * S * sizeof *y);
    assert_non_null(t);
    assert_non_null(y);
    for (size_t i = 0; i < R * S; i++) {
        double rev = (double)i / S;
        t[i] = rev < 20.0 ? rev / 10.0 : 2.0 + (rev - 20.0) / 30.0;
        y[i] = (rev < 20.0 ? 1.0 : 2.0) * cos(5.0 * 2.0 * M_PI * rev);
    }
    gb_ordermap_options o;
    gb_ordermap_options_init(&o);
    o.samples_per_rev = S;
    o.window_revs = 2;
    o.overlap = 0.0;
    o.orders_max = 10.0;
    o.rpm_step = 100.0;
    gb_ordermap *m = create_from_times(&o, R, t);
    assert_non_null(m);
    size_t nb, nl;
    const double *rpm;
    const size_t *frames;
    gb_ordermap_bins(m, &nb, &rpm, &frames, NULL);
    gb_ordermap_axis(m, &nl, NULL);
    assert_int_equal(nb, 2);
    assert_close(rpm[0], 600.0, 0.0, 0.0);
    assert_close(rpm[1], 1800.0, 0.0, 0.0);
    assert_int_equal(frames[0], 10);
    assert_int_equal(frames[1], 10);
    gb_ordermap_work *w = gb_ordermap_work_create(m);
    double *a = malloc(nb * nl * sizeof *a);
    assert_int_equal(gb_ordermap_execute(m, w, y, a), GB_OK);
    assert_close(a[0 * nl + 10], 1.0, 1e-12, 0.0);
    assert_close(a[1 * nl + 10], 2.0, 1e-12, 0.0);
    gb_ordermap_work_destroy(w);
    gb_ordermap_destroy(m);
    /* automatic step: range 1200 / 50 = 24 -> 50 rpm */
    o.rpm_step = 0.0;
    m = create_from_times(&o, R, t);
    assert_non_null(m);
    double step;
    gb_ordermap_bins(m, NULL, NULL, NULL, &step);
    assert_close(step, 50.0, 0.0, 0.0);
    gb_ordermap_destroy(m);
    free(a);
    free(t);
    free(y);
}

static void test_array_errors(void **state)
{
    const size_t S = 16, R = 3;
    double t[48];
    for (size_t i = 0; i < R * S; i++)
        t[i] = (double)i * 1e-3;
    gb_ordermap_options o;
    gb_ordermap_options_init(&o);
    o.samples_per_rev = S;
    o.orders_max = 4.0;
    o.window_revs = 4;
    double one = 1000.0;
    assert_null(gb_ordermap_create(&o, R, &one, 1));   /* 3 revolutions, frames of 4 */
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "3 whole revolutions, fewer than one frame of 4"));
    o.window_revs = 1;
    o.samples_per_rev = 15;
    assert_null(create_from_times(&o, R, t));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o.samples_per_rev = S;
    o.orders_max = 8.0;                          /* S/2 */
    assert_null(create_from_times(&o, R, t));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o.orders_max = 4.0;
    o.overlap = 1.0;
    assert_null(create_from_times(&o, R, t));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o.overlap = 0.5;
    o.rpm_step = -1.0;
    assert_null(create_from_times(&o, R, t));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o.rpm_step = 0.0;
    double bad[2] = { 1000.0, -1.0 };             /* a speed that is not > 0 */
    o.window_revs = 2;
    assert_int_equal(gb_ordermap_frame_count(&o, R, NULL), 2);
    assert_null(gb_ordermap_create(&o, R, bad, 2));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    bad[1] = 1000.0;
    assert_null(gb_ordermap_create(&o, R, bad, 1));   /* the wrong count */
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "1 frame speeds for 2 frames"));
    assert_null(gb_ordermap_create(NULL, R, bad, 2));
    gb_ordermap_destroy(NULL);
    gb_ordermap_work_destroy(NULL);
    gb_ordermap_result_destroy(NULL);
    gb_freqmap_options fo;
    gb_freqmap_options_init(&fo);
    fo.fs = 1000.0;
    fo.frame = 64;
    double r1 = 1000.0;
    assert_null(gb_ordermap_create_frequency(&fo, 32, &r1, 1));   /* shorter than one frame */
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_null(gb_ordermap_create_frequency(&fo, 64, &r1, 2));   /* wrong number of speeds */
    assert_int_equal(gb_error_code(), GB_EINVAL);
    r1 = -5.0;
    assert_null(gb_ordermap_create_frequency(&fo, 64, &r1, 1));
    assert_int_equal(gb_error_code(), GB_EINVAL);
}

static void test_array_frequency(void **state)
{
    gb_freqmap_options fo;
    gb_freqmap_options_init(&fo);
    fo.fs = 25600.0;
    fo.frame = 256;           /* 100 Hz lines */
    fo.max_frequency_hz = 5000.0;
    fo.rpm_step = 10.0;
    const size_t n = 4096;
    size_t hop, nf = gb_freqmap_frame_count(&fo, n, &hop);
    assert_int_equal(hop, 128);
    assert_int_equal(nf, (n - 256) / 128 + 1);
    double *rpm = malloc(nf * sizeof *rpm), *y = malloc(n * sizeof *y);
    for (size_t f = 0; f < nf; f++)
        rpm[f] = 1000.0 + 10.0 * (double)f;
    for (size_t i = 0; i < n; i++)
        y[i] = 1.3 * sin(2.0 * M_PI * 1000.0 * (double)i / fo.fs + 0.4);
    gb_ordermap *m = gb_ordermap_create_frequency(&fo, n, rpm, nf);
    assert_non_null(m);
    size_t nl, nb;
    const double *axis;
    gb_ordermap_axis(m, &nl, &axis);
    gb_ordermap_bins(m, &nb, NULL, NULL, NULL);
    assert_int_equal(nl, 51);
    assert_close(axis[10], 1000.0, 0.0, 1e-15);
    assert_int_equal(nb, nf);
    gb_ordermap_work *w = gb_ordermap_work_create(m);
    double *a = malloc(nb * nl * sizeof *a);
    assert_int_equal(gb_ordermap_execute(m, w, y, a), GB_OK);
    for (size_t b = 0; b < nb; b++) {
        assert_close(a[b * nl + 10], 1.3, 1e-12, 0.0);
        assert_close(a[b * nl + 9], 0.65, 1e-12, 0.0);
    }
    gb_ordermap_work_destroy(w);
    gb_ordermap_destroy(m);
    free(a);
    free(rpm);
    free(y);
}

/* ---- the run-up recording -------------------------------------------------------- */
static gb_recording *runup_recording(void)
{
    gb_recording *rec = gb_recording_create();
    assert_non_null(rec);
    const size_t n = (size_t)(DUR * FS);
    const double theta_rate = 5000.0;
    const size_t nth = (size_t)(DUR * theta_rate) + 10;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    assert_non_null(th);
    assert_non_null(x);
    for (size_t k = 0; k < nth; k++)
        th[k] = theta_runup((double)k / theta_rate);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 1);
    so.phase = 0.0;
    assert_int_equal(gb_pulse_synthesize(th, nth, theta_rate, x, n, FS, &so, NULL, NULL), GB_OK);
    assert_int_equal(gb_recording_add(rec, "tach", "V", FS, x, n), GB_OK);
    assert_int_equal(gb_recording_set_ppr(rec, 0, 1), GB_OK);
    for (size_t i = 0; i < n; i++) {
        double t = (double)i / FS, tt = theta_runup(t);
        double rpm = (RPM0 + (RPM1 - RPM0) * t / DUR);
        double complex h = frf(rpm);
        x[i] = 1.0 * cos(tt + 0.3) + 0.5 * cos(3.57 * tt + 1.0) + 0.8 * cabs(h) * cos(K_RES * tt + carg(h)) +
               0.3 * cos(12.0 * tt - 0.5);
    }
    assert_int_equal(gb_recording_add(rec, "acc", "m/s2", FS, x, n), GB_OK);
    for (size_t i = 0; i < n; i++)
        x[i] = 0.7 * cos(2.0 * theta_runup((double)i / FS));
    assert_int_equal(gb_recording_add(rec, "acc2", "m/s2", FS, x, n), GB_OK);
    free(th);
    free(x);
    return rec;
}

static int setup(void **state)
{
    *state = runup_recording();
    return *state == NULL;
}

static int teardown(void **state)
{
    gb_recording_destroy(*state);
    return 0;
}

static size_t line_of(const gb_ordermap_result *r, double order)
{
    for (size_t j = 0; j < r->n_axis; j++)
        if (fabs(r->axis[j] - order) < 1e-9)
            return j;
    fail_msg("order %g is not on the axis", order);
    return 0;
}

static void run_options(gb_ordermap_run_options *o)
{
    gb_ordermap_run_options_init(o);
    o->chain.tach = "tach";
    o->orders_max = 15.0;
    o->rpm_step = 10.0;
}

static void test_runup_orders_and_resonance(void **state)
{
    const gb_recording *rec = *state;
    gb_ordermap_run_options o;
    run_options(&o);
    o.threads = 1;
    gb_ordermap_result *r = gb_ordermap_run(rec, &o);
    assert_non_null(r);
    /* the fine grid: > 0.55 fs / (0.95 x 10 rev/s) + 15 + 1 points, 5-smooth */
    assert_int_equal(r->samples_per_rev, 1500);
    assert_int_equal(r->window_revs, 4);
    assert_int_equal(r->n_channels, 2);
    assert_string_equal(r->channels[0].name, "acc");
    assert_string_equal(r->channels[0].unit, "m/s2");
    assert_true(r->rpm[0] < 650.0 && r->rpm[r->n_rpm - 1] > 2950.0);
    const size_t L = r->n_axis, j1 = line_of(r, 1.0), j8 = line_of(r, 8.0), j12 = line_of(r, 12.0);
    const double *a = r->channels[0].amplitude;
    /* the reference of order 8: the power average over each bin's frames of 0.8 |H| */
    double worst1 = 0.0, worst12 = 0.0, worst8 = 0.0, worst2 = 0.0;
    const double rpm_res = 60.0 * FN * sqrt(1.0 - 2.0 * ZETA * ZETA) / K_RES;
    size_t f = 0, peak = 0;
    for (size_t b = 0; b < r->n_rpm; b++) {
        double p = 0.0;
        for (size_t k = 0; k < r->frames_per_bin[b]; k++, f++)
            p += pow(0.8 * cabs(frf(r->frame_rpm[f])), 2);
        double ref8 = sqrt(p / (double)r->frames_per_bin[b]);
        worst1 = fmax(worst1, fabs(a[b * L + j1] / 1.0 - 1.0));
        worst12 = fmax(worst12, fabs(a[b * L + j12] / 0.3 - 1.0));
        worst2 = fmax(worst2, fabs(r->channels[1].amplitude[b * L + line_of(r, 2.0)] / 0.7 - 1.0));
        if (fabs(r->rpm[b] / rpm_res - 1.0) > 0.1)
            worst8 = fmax(worst8, fabs(a[b * L + j8] / ref8 - 1.0));
        if (a[b * L + j8] > a[peak * L + j8])
            peak = b;
    }
    assert_int_equal(f, r->n_frames);
    print_message("order 1: %.2e, order 12: %.2e, order 8 away from resonance: %.2e, acc2 order 2: %.2e\n",
                  worst1, worst12, worst8, worst2);
    assert_true(worst1 < 0.01);
    assert_true(worst12 < 0.01);
    assert_true(worst8 < 0.01);
    assert_true(worst2 < 0.01);
    /* the resonance speed: parabola through the order-8 cut's peak and its neighbours */
    assert_true(peak > 0 && peak + 1 < r->n_rpm);
    double x0 = r->rpm[peak - 1], x1 = r->rpm[peak], x2 = r->rpm[peak + 1];
    double y0 = a[(peak - 1) * L + j8], y1 = a[peak * L + j8], y2 = a[(peak + 1) * L + j8];
    double d1 = (y1 - y0) / (x1 - x0), d2 = (y2 - y1) / (x2 - x1);
    double c2 = (d2 - d1) / (x2 - x0);
    double xpk = 0.5 * (x0 + x1) - d1 / (2.0 * c2);
    print_message("resonance at %.2f rpm from the map, %.2f rpm closed form (%.3f %%)\n", xpk, rpm_res,
                  100.0 * (xpk / rpm_res - 1.0));
    assert_true(fabs(xpk / rpm_res - 1.0) < 0.005);
    /* two threads: the same bits */
    o.threads = 2;
    gb_ordermap_result *r2 = gb_ordermap_run(rec, &o);
    assert_non_null(r2);
    assert_int_equal(r2->n_rpm, r->n_rpm);
    for (size_t c = 0; c < 2; c++)
        assert_memory_equal(r2->channels[c].amplitude, r->channels[c].amplitude, r->n_rpm * L * sizeof(double));
    gb_ordermap_result_destroy(r2);
    gb_ordermap_result_destroy(r);
}

static void test_runup_fractional_order(void **state)
{
    const gb_recording *rec = *state;
    gb_ordermap_run_options o;
    run_options(&o);
    o.resolution = 0.01;        /* 100 revolutions per frame: 3.57 is on the axis */
    o.rpm_step = 0.0;
    const char *ch[1] = { "acc" };
    o.chain.channels = ch;
    o.chain.n_channels = 1;
    gb_ordermap_result *r = gb_ordermap_run(rec, &o);
    assert_non_null(r);
    assert_int_equal(r->window_revs, 100);
    const size_t j = line_of(r, 3.57), L = r->n_axis;
    double worst = 0.0;
    for (size_t b = 0; b < r->n_rpm; b++)
        worst = fmax(worst, fabs(r->channels[0].amplitude[b * L + j] / 0.5 - 1.0));
    print_message("order 3.57 over %zu bins: worst %.2e\n", r->n_rpm, worst);
    assert_true(worst < 0.01);
    gb_ordermap_result_destroy(r);
    /* too few revolutions: 1000 per frame */
    o.resolution = 0.001;
    assert_null(gb_ordermap_run(rec, &o));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "fewer than one frame of 1000"));
    o.resolution = 0.3;         /* not 1/W */
    assert_null(gb_ordermap_run(rec, &o));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    o.resolution = 0.25;
    o.chain.tach = "nope";
    assert_null(gb_ordermap_run(rec, &o));
    assert_int_equal(gb_error_code(), GB_ENOTFOUND);
}

static void test_runup_frequency_map(void **state)
{
    const gb_recording *rec = *state;
    gb_ordermap_run_options o;
    run_options(&o);
    o.frequency = 1;
    o.resolution_hz = 12.5;     /* 2048 samples */
    o.max_frequency_hz = 1000.0;
    o.rpm_step = 50.0;
    gb_ordermap_result *r = gb_ordermap_run(rec, &o);
    assert_non_null(r);
    assert_int_equal(r->frame_len, 2048);
    assert_int_equal(r->n_axis, 81);
    assert_close(r->fs, FS, 0.0, 0.0);
    /* each frame's speed is the run-up's at its centre */
    for (size_t f = 0; f < r->n_frames; f++) {
        double want = RPM0 + (RPM1 - RPM0) * r->frame_time_s[f] / DUR;
        assert_close(r->frame_rpm[f], want, 0.0, 1e-3);
    }
    /* order 12: the largest line within 40 Hz of 12 rpm / 60 sits there within a line and
     * the half-bin's speed (order 8 is 0.53 at 380 Hz, more than order 12's 0.3) */
    const size_t L = r->n_axis;
    for (size_t b = 0; b < r->n_rpm; b++) {
        double f12 = 12.0 * r->rpm[b] / 60.0;
        if (f12 < 420.0 || f12 > 580.0)
            continue;
        size_t best = 0;
        for (size_t j = 0; j < L; j++)
            if (fabs(r->axis[j] - f12) <= 40.0 &&
                (best == 0 || r->channels[0].amplitude[b * L + j] > r->channels[0].amplitude[b * L + best]))
                best = j;
        assert_true(fabs(r->axis[best] - f12) <= 12.5 + 25.0 / 2.0 * 12.0 / 60.0);
    }
    gb_ordermap_result_destroy(r);
}

int main(void)
{
    const struct CMUnitTest arrays[] = {
        cmocka_unit_test(test_array_known_orders),
        cmocka_unit_test(test_array_bins_and_power_average),
        cmocka_unit_test(test_array_errors),
        cmocka_unit_test(test_array_frequency),
    };
    const struct CMUnitTest runup[] = {
        cmocka_unit_test(test_runup_orders_and_resonance),
        cmocka_unit_test(test_runup_fractional_order),
        cmocka_unit_test(test_runup_frequency_map),
    };
    int rc = cmocka_run_group_tests(arrays, NULL, NULL);
    return rc + cmocka_run_group_tests(runup, setup, teardown);
}
