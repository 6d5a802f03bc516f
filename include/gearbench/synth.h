/* gearbench/synth.h — the synthetic bench: what a real test bench adds to the LP model
 * (docs/synth.md; paper sections 4 and 5.2), and the seeded generator of
 * the shipped campaign datasets/campaign/ (`gearbench synth`).
 *
 * A bench recording is made from a gb_simulate run of the "true gearbox" (the model's
 * parameter file plus a few documented deviations a real gearbox has from its model),
 * driven by a motor with a speed ripple (gb_params.speed_ripple_*), then:
 *  - tachometers: zebra tapes with a butt joint and printing errors (gb_tape_synth_angles),
 *    pulses re-synthesised from the simulated shaft angles (gb_pulse_synthesize:
 *    band-limited like a DAQ), level noise and a little line hum;
 *  - accelerometers: bearing force -> housing path (gb_housing: mass line 1/m_eff plus
 *    housing resonances, AC coupling), plus line-frequency pick-up (50 Hz and
 *    harmonics), bearing tones at non-integer shaft orders and sensor noise;
 *  - ADC quantisation (gb_adc_quantize), float32 HDF5 storage, deflate.
 * Every random number comes from gb_rng (xoshiro256**, seeded with splitmix64) on a
 * stream per tape, test and channel, so a test's data depend only on the seed and the
 * test, not on which other tests are generated: the same seed on the same build gives
 * the same bytes of channel data (the simulation itself is deterministic, but other
 * CPUs or libm builds may round differently).
 *
 * Errors: GB_EINVAL (bad options), GB_ECONFIG (parameters, --set, test names),
 * GB_ENOINPUT, GB_ECANTCREAT / GB_EIO (outputs), GB_ENOMEM; nothing here prints.
 * Thread safety: gb_rng and gb_housing belong to one thread; everything else takes
 * const inputs and may run concurrently (the HDF5 writes are serialised by the
 * recording layer). */
#ifndef GEARBENCH_SYNTH_H
#define GEARBENCH_SYNTH_H

#include "gearbench/api.h"

#include <stddef.h>
#include <stdint.h>

#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/progress.h"
#include "gearbench/recording.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- deterministic random numbers ------------------------------------------------- */
/* xoshiro256** (Blackman and Vigna 2018): period 2^256 - 1, plain data, copyable. */
typedef struct gb_rng {
    uint64_t s[4];
    int has_spare;     /* gb_rng_normal makes deviates in pairs */
    double spare;
} gb_rng;

/* Seed a generator for stream `stream` of seed `seed`: the state is four splitmix64
 * outputs from seed and stream mixed, so distinct (seed, stream) give independent
 * sequences (and never the all-zero state). */
GB_API void gb_rng_seed(gb_rng *r, uint64_t seed, uint64_t stream);
GB_API uint64_t gb_rng_u64(gb_rng *r);
/* Uniform in [0, 1) with 53 random bits. */
GB_API double gb_rng_uniform(gb_rng *r);
/* Standard normal (Marsaglia's polar method; uses log and sqrt only). */
GB_API double gb_rng_normal(gb_rng *r);

/* ---- the housing path: bearing force -> acceleration ------------------------------ */
#define GB_HOUSING_MAX_MODES 4

typedef struct gb_housing_mode {
    double frequency_Hz;   /* natural frequency, (0, fs / 2) */
    double damping_ratio;  /* (0, 1) */
    double modal_mass_kg;  /* > 0: the mode's high-frequency accelerance is 1 / this */
} gb_housing_mode;

/* Point accelerance of the housing near a bearing (the paper assumes a flat FRF there):
 *   A(f) = H_ac(f) [ 1 / m_eff + sum_r (1 / m_r) w^2 / (w_r^2 - w^2 + 2 j zeta_r w_r w) ]
 * with w = 2 pi f, H_ac(f) = j f / (f_c + j f) the accelerometer's AC coupling (first
 * order high-pass at highpass_Hz; 0 = DC coupled). Below the resonances A is the flat
 * mass line 1 / m_eff, (m/s^2)/N. */
typedef struct gb_housing_options {
    double effective_mass_kg;   /* m_eff > 0 */
    size_t n_modes;             /* <= GB_HOUSING_MAX_MODES */
    gb_housing_mode modes[GB_HOUSING_MAX_MODES];
    double highpass_Hz;         /* >= 0, < fs / 2 */
} gb_housing_options;

typedef struct gb_housing gb_housing;

/* Plan the digital filter at sample rate fs (Hz): each mode and the high-pass by the
 * bilinear transform pre-warped at its own frequency, so resonances and corner are
 * exact; elsewhere a mode sees a warped frequency (far below f_r it sees
 * f (pi f_r / fs) / tan(pi f_r / fs): 1.7 % low for 1850 Hz at 25.6 kHz), which moves
 * the mass-line band's gain by the mode's small share only (2.4e-5 at 30 Hz for the
 * shipped housings). NULL with GB_EINVAL for an option out of range. */
GB_API gb_housing *gb_housing_create(const gb_housing_options *opt, double fs);
GB_API void gb_housing_destroy(gb_housing *h);
/* Filter force[n] (N) into acc[n] (m/s^2); in place allowed (acc == force). The
 * filters start settled on the record's mean force (the record is a window of a
 * stationary signal and the AC-coupled sensor has been on for a while), so neither the
 * mean nor the fluctuation at t = 0 starts a transient of the 1 Hz high-pass. Never
 * allocates. GB_EINVAL for NULL arrays; GB_EDATA for a non-finite force. */
GB_API int gb_housing_execute(gb_housing *h, const double *force, double *acc, size_t n);
/* The planned digital filter's complex response at f (Hz, [0, fs/2]): *re, *im. */
GB_API int gb_housing_response(const gb_housing *h, double f, double *re, double *im);
/* The analogue accelerance A(f) above, from the options alone. */
GB_API int gb_housing_options_response(const gb_housing_options *opt, double f, double *re,
                                double *im);

/* ---- zebra tape geometry ---------------------------------------------------------- */
typedef struct gb_tape_errors {
    double joint_fraction;   /* the butt joint: the stripe across the joint is this
                                fraction of the pitch short, [0, 0.5) (0.03 = 3 %); the
                                other stripes are printed at 2 pi / (ppr - joint) */
    double print_sigma;      /* rms printing error of each edge position, fraction of the
                                pitch, [0, 0.05); the deviates are clipped at 3 sigma */
} gb_tape_errors;

/* Rising-edge angles[ppr] (rad) of a tape with those errors: angles[0] = 0, increasing,
 * < 2 pi; the joint stripe is the last one (from edge ppr - 1 to edge 0 + 2 pi).
 * Random numbers from rng. ppr in [2, 1e6]. GB_EINVAL otherwise. */
GB_API int gb_tape_synth_angles(int ppr, const gb_tape_errors *e, gb_rng *rng, double *angles);

/* ---- ADC ---------------------------------------------------------------------------- */
/* Quantise x[n] in place as a `bits`-bit converter over [-full_scale, full_scale):
 * LSB = full_scale / 2^(bits - 1), round to nearest, clip at the ends. A full scale that
 * is a power of two makes every code exactly representable as a float32 of up to 24
 * bits. *clipped (may be NULL) counts clipped samples. bits in [2, 32], full_scale > 0
 * (GB_EINVAL); a NaN stays NaN. */
GB_API int gb_adc_quantize(double *x, size_t n, double full_scale, int bits, size_t *clipped);

/* ---- the synthetic bench -------------------------------------------------------------- */
#define GB_SYNTH_VERSION 1
#define GB_SYNTH_MAX_TESTS 16
#define GB_SYNTH_MAX_DEVIATIONS 16
#define GB_SYNTH_LINE_HARMONICS 6
#define GB_SYNTH_TONES 4

/* One operating point of the campaign and its motor speed ripple. */
typedef struct gb_synth_test {
    char name[48];              /* "1200rpm_4Nm" */
    double worm_speed_rpm;      /* > 0 */
    double gear_torque_Nm;      /* >= 0 */
    double ripple_pct;          /* operation.speed_ripple_pct of the true gearbox's motor */
    double ripple_order;        /* operation.speed_ripple_order (0: use ripple_Hz) */
    double ripple_Hz;           /* operation.speed_ripple_hz */
    /* a run-up test (docs/synth.md "The run-up test"): the motor's speed law
     * "ramp:RPM0:RPM1:SECONDS" (operation.speed_profile; worm_speed_rpm is RPM0), recorded
     * for its SECONDS whatever duration_s / revolutions say; "" for a steady test. A law
     * has no ripple (the model refuses both): ripple_pct must be 0 */
    char speed_profile[64];
} gb_synth_test;

/* A tone that the accelerometers pick up but the model does not have: amplitude
 * (m/s^2) at a shaft order (of the worm or the gear angle: follows the speed) or at a
 * fixed frequency (order 0). */
typedef struct gb_synth_tone {
    int shaft;                 /* 0 worm, 1 gear */
    double order;              /* shaft order (a bearing defect order is not an integer) */
    double frequency_Hz;       /* used when order == 0 */
    double amplitude[2];       /* m/s^2 on the worm and the gear accelerometer (every
                                  direction, with a random phase per direction) */
} gb_synth_tone;

/* Everything the synthetic bench adds, with the documented defaults of the shipped
 * campaign (gb_synth_config_init; the numbers are in docs/synth.md). */
typedef struct gb_synth_config {
    uint64_t seed;                              /* 1 */
    double duration_s;                          /* recorded per test (s); 0: `revolutions`
                                                   worm revolutions at the test's speed */
    double revolutions;                         /* 68: 3.4 s at 1200 rpm, 1.94 s at 2100;
                                                   2.27 gear revolutions, so that the gear
                                                   tape can be matched to its calibration
                                                   (gb_tape_match needs 2 revolutions) */
    double settle_s;                            /* simulated first: 0.2 s, plus a random
                                                   0..0.05 s per test (the recording does
                                                   not start at the same shaft angle) */
    size_t n_tests;
    gb_synth_test tests[GB_SYNTH_MAX_TESTS];    /* the paper's Table 4: 3 x 3 */
    /* the true gearbox: "section.key=value" applied to the model's parameters */
    size_t n_deviations;
    char deviations[GB_SYNTH_MAX_DEVIATIONS][96];
    /* tachometers */
    gb_tape_errors worm_tape, gear_tape;        /* joint 3 % / 2 %, print 0.3 % / 0.3 % */
    double tach_low_V, tach_high_V;             /* 0.4, 4.6 V */
    double tach_noise_V;                        /* 0.5 mV rms white */
    double tach_hum_V;                          /* 2 mV at the line frequency */
    double tach_bandwidth;                      /* 0.9 of Nyquist (the DAQ's filter) */
    double tach_full_scale_V;                   /* +-8 V, 24 bit */
    /* accelerometers: [body][direction] housing path */
    gb_housing_options housing[2][3];
    double acc_noise;                           /* m/s^2 rms white */
    double line_Hz;                             /* 50 */
    double line_amplitude[GB_SYNTH_LINE_HARMONICS]; /* m/s^2 at 50, 100, ... Hz */
    size_t n_tones;
    gb_synth_tone tones[GB_SYNTH_TONES];
    double acc_full_scale;                      /* +-1024 m/s^2, 24 bit */
    int adc_bits;                               /* 24 */
    /* the calibration recording (docs/tach.md): an unloaded run, brake released, the speed
     * drifting slowly; no TE and no speed fluctuation synchronous with a shaft */
    double cal_start_rpm, cal_end_rpm;          /* 1200 -> 1205 rpm */
    double cal_duration_s;                      /* 5 s: 3.3 gear revolutions */
} gb_synth_config;

/* The shipped campaign's configuration (seed 1). Always GB_OK. */
GB_API int gb_synth_config_init(gb_synth_config *cfg);

/* The true gearbox: *truth = *model, integrated by CVODE (whatever the model's
 * integrator: the synthetic bench's recordings do not follow the model's default), with
 * cfg's deviations applied (gb_params_set; a deviation may name another integrator);
 * GB_ECONFIG naming the deviation that fails. */
GB_API int gb_synth_truth(const gb_synth_config *cfg, const gb_params *model, gb_params *truth);

/* Stream numbers of gb_rng for the campaign (documented so that a reader can
 * reproduce a channel): tapes, and each test's channels. */
#define GB_SYNTH_STREAM_WORM_TAPE 1
#define GB_SYNTH_STREAM_GEAR_TAPE 2
#define GB_SYNTH_STREAM_TEST(i, ch) (1000u + 16u * (uint64_t)(i) + (uint64_t)(ch))

/* The tapes of the campaign: worm[worm_ppr] and gear[gear_ppr] stripe angles and the
 * angle of each tape's edge 0 on its shaft (*worm_phase, *gear_phase, rad), from the
 * seed (the same tapes in every recording, as on a real bench). */
GB_API int gb_synth_tapes(const gb_synth_config *cfg, int worm_ppr, int gear_ppr, double *worm,
                   double *gear, double *worm_phase, double *gear_phase);

/* One bench recording: test cfg->tests[index] on the true gearbox `truth` (from
 * gb_synth_truth: its operation keys are replaced by the test's). Channels tach_worm,
 * tach_gear (V, ppr attributes), acc_worm_x|y|z, acc_gear_x|y|z (m/s^2) at the truth's
 * sample rate, values quantised; /meta speed_rpm, torque_Nm, seed, generator,
 * generator_version, description and the effects' numbers. *out is new (caller
 * destroys). progress may be NULL. */
GB_API int gb_synth_bench_recording(const gb_synth_config *cfg, const gb_params *truth, size_t index,
                             gb_recording **out, gb_progress_fn progress, void *user);

/* The calibration recording (docs/tach.md): an unloaded run with the brake released and
 * the controller holding the speed (no TE, no speed fluctuation synchronous with either
 * shaft), the speed drifting linearly from cal_start_rpm to cal_end_rpm over
 * cal_duration_s; kinematic angles theta_g = theta_w Z_w / Z_g (what the model gives
 * at no load: the teeth touch without force) through the same tapes and DAQ as the
 * tests: channels tach_worm and tach_gear, for both tapes' geometry. A slow drift
 * matters: gb_tape_estimate is exact for a constant speed and biased to second order
 * by a speed change within a revolution (a 1500 -> 1200 rpm coast-down over 5 s leaves
 * 4e-5 rad rms on the gear stripes, 1.5e-6 m of TE). */
GB_API int gb_synth_calibration_recording(const gb_synth_config *cfg, const gb_params *truth,
                                   gb_recording **out);

/* Name of the calibration in test selections and of its file (calibration.h5). */
#define GB_SYNTH_CALIBRATION "calibration"

typedef struct gb_synth_campaign_options {
    const char *params_path;          /* the model's parameter file; NULL: the default
                                         (gb_params_default_path) */
    const char *const *sets;          /* "section.key=value" for the true gearbox, applied
                                         after the deviations */
    size_t n_sets;
    const char *const *tests;         /* names to generate (tests and/or "calibration");
                                         NULL: every test and the calibration */
    size_t n_tests;
    gb_write_options write;           /* HDF5, float32, deflate 9 */
    gb_progress_fn progress;          /* fraction of the campaign done; may be NULL */
    void *progress_user;
} gb_synth_campaign_options;

GB_API void gb_synth_campaign_options_init(gb_synth_campaign_options *opt);

/* Write the campaign folder `dir` (created with its parents when missing; files in it
 * replaced one by one, each atomically): bench/NAME.h5 for each selected test,
 * calibration.h5 when selected, and campaign.ini (the selected tests, [pairs] acc_* =
 * bearing_*, [tolerances], tape_calibration when the calibration is generated, and
 * params = the model's parameter file, as a path relative to dir). Files not selected
 * are left alone. *bytes (may be NULL) receives the total size written. GB_ENOTFOUND
 * for an unknown test name, GB_EINVAL for a repeated one. */
GB_API int gb_synth_campaign(const gb_synth_config *cfg, const gb_synth_campaign_options *opt,
                      const char *dir, size_t *bytes);

#ifdef __cplusplus
}
#endif
#endif
