/* Gear condition indicators of a TSA (docs/indicators.md): the TSA's spectrum over one
 * revolution splits it into the regular signal (mesh harmonics k Z), their first-order
 * sidebands (k Z +- 1) and the rest; from these the residual and difference signals,
 * the envelope of the mesh band (NB4), and the moment and amplitude ratios of Stewart
 * (FM0, FM4), Zakrajsek, Townsend & Decker (NA4, NB4, M6A, M8A), Swansson (energy
 * ratio), Lebold et al. (sideband level factor) and Hanna et al. (SER). */
#include "gearbench/indicators.h"
#include "gearbench/error.h"
#include "fftw_plan.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct gb_indicators {
    size_t S, half;             /* samples per revolution, S/2 */
    gb_indicator_options opt;
    size_t harmonics, ser_n, nb4_h;
    double *in, *out;           /* [S] the plans' real buffers */
    fftw_complex *spec, *work;  /* [S/2 + 1]: the TSA's spectrum, a masked copy */
    fftw_plan fwd, inv;
    unsigned char *kind;        /* [S/2 + 1]: 0 other, 1 mean, 2 mesh, 3 sideband */
    double *env_re;             /* [S] each signal while its moments are taken */
    size_t run;                 /* M */
    double run_var_res, run_var_env;   /* sums of the run's variances */
};

enum { K_OTHER = 0, K_MEAN = 1, K_MESH = 2, K_SIDE = 3 };

/* a signal with less than this fraction of the TSA's rms holds nothing but rounding */
#define EMPTY_RMS 1e-12

void gb_indicator_options_init(gb_indicator_options *opt, size_t mesh_order)
{
    if (opt == NULL)
        return;
    memset(opt, 0, sizeof *opt);
    opt->mesh_order = mesh_order;
    opt->ser_sidebands = 6;
}

void gb_indicators_destroy(gb_indicators *ind)
{
    if (ind == NULL)
        return;
    gb_fftw_destroy(ind->fwd);
    gb_fftw_destroy(ind->inv);
    fftw_free(ind->in);
    fftw_free(ind->out);
    fftw_free(ind->spec);
    fftw_free(ind->work);
    free(ind->kind);
    free(ind->env_re);
    free(ind);
}

void gb_indicators_reset(gb_indicators *ind)
{
    if (ind == NULL)
        return;
    ind->run = 0;
    ind->run_var_res = ind->run_var_env = 0.0;
}

gb_indicators *gb_indicators_create(size_t samples_per_rev, const gb_indicator_options *opt)
{
    const size_t S = samples_per_rev;
    if (opt == NULL) {
        gb_error_set(GB_EINVAL, "indicators: NULL options");
        return NULL;
    }
    if (S < 8 || S % 2 != 0 || S > ((size_t)1 << 24)) {
        gb_error_set(GB_EINVAL, "indicators: samples per revolution must be even and in [8, 2^24], not %zu",
                     S);
        return NULL;
    }
    const size_t Z = opt->mesh_order, half = S / 2;
    if (Z < 3) {
        gb_error_set(GB_EINVAL, "indicators: mesh order %zu leaves nothing between the mesh harmonics "
                     "and their first sidebands (every order is one of them): give the number of "
                     "teeth of the gear whose revolutions the TSA spans (at least 3), e.g. the "
                     "gear's TSA over its own tach with --mesh-order Z_g", Z);
        return NULL;
    }
    if (Z + 1 > half) {
        gb_error_set(GB_EINVAL, "indicators: mesh order %zu and its upper sideband need S/2 >= %zu; "
                     "%zu samples per revolution give %zu: raise the samples per revolution", Z, Z + 1,
                     S, half);
        return NULL;
    }
    gb_indicators *ind = calloc(1, sizeof *ind);
    if (ind == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    ind->S = S;
    ind->half = half;
    ind->opt = *opt;
    ind->in = fftw_malloc(S * sizeof *ind->in);
    ind->out = fftw_malloc(S * sizeof *ind->out);
    ind->spec = fftw_malloc((half + 1) * sizeof *ind->spec);
    ind->work = fftw_malloc((half + 1) * sizeof *ind->work);
    ind->kind = calloc(half + 1, 1);
    ind->env_re = malloc(S * sizeof *ind->env_re);
    if (ind->in == NULL || ind->out == NULL || ind->spec == NULL || ind->work == NULL ||
        ind->kind == NULL || ind->env_re == NULL) {
        gb_indicators_destroy(ind);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    ind->fwd = gb_fftw_plan_r2c((int)S, ind->in, ind->spec);
    ind->inv = gb_fftw_plan_c2r((int)S, ind->work, ind->out);
    if (ind->fwd == NULL || ind->inv == NULL) {
        gb_indicators_destroy(ind);
        gb_error_set(GB_ENOMEM, "indicators: cannot plan FFTs of %zu points", S);
        return NULL;
    }
    ind->kind[0] = K_MEAN;
    for (size_t k = Z; k <= half; k += Z) {
        ind->kind[k] = K_MESH;
        ind->harmonics++;
    }
    for (size_t k = Z; k <= half; k += Z) {
        if (ind->kind[k - 1] == K_OTHER)
            ind->kind[k - 1] = K_SIDE;
        if (k + 1 <= half && ind->kind[k + 1] == K_OTHER)
            ind->kind[k + 1] = K_SIDE;
    }
    size_t n = opt->ser_sidebands;
    if (n > Z - 1)
        n = Z - 1;
    if (Z + n > half - 1)
        n = half - 1 >= Z ? half - 1 - Z : 0;
    ind->ser_n = n;
    ind->nb4_h = opt->nb4_halfwidth > 0 ? opt->nb4_halfwidth : (Z - 1) / 2;
    if (ind->nb4_h > Z - 1)
        ind->nb4_h = Z - 1;
    return ind;
}

/* single-sided peak amplitude of bin k (docs/angle.md: A for A cos(k theta + phi)) */
static double amplitude(const gb_indicators *ind, size_t k)
{
    const double m = hypot(ind->spec[k][0], ind->spec[k][1]) / (double)ind->S;
    return k == 0 || k == ind->half ? m : 2.0 * m;
}

/* out[S] = the inverse of the spectrum's bins that `keep` selects (times -i with
 * `hilbert`: the Hilbert transform of that part), scaled to the signal */
static void synthesise(gb_indicators *ind, int (*keep)(const gb_indicators *, size_t), int hilbert,
                       double *out)
{
    const size_t half = ind->half, S = ind->S;
    for (size_t k = 0; k <= half; k++) {
        if (keep(ind, k)) {
            ind->work[k][0] = hilbert ? ind->spec[k][1] : ind->spec[k][0];
            ind->work[k][1] = hilbert ? -ind->spec[k][0] : ind->spec[k][1];
        } else {
            ind->work[k][0] = ind->work[k][1] = 0.0;
        }
    }
    fftw_execute(ind->inv);
    const double scale = 1.0 / (double)S;
    for (size_t j = 0; j < S; j++)
        out[j] = ind->out[j] * scale;
}

static int keep_regular(const gb_indicators *ind, size_t k)
{
    return ind->kind[k] == K_MESH || (ind->opt.regular_sidebands && ind->kind[k] == K_SIDE);
}

static int keep_residual(const gb_indicators *ind, size_t k)
{
    return ind->kind[k] == K_OTHER || (!ind->opt.regular_sidebands && ind->kind[k] == K_SIDE);
}

static int keep_difference(const gb_indicators *ind, size_t k)
{
    return ind->kind[k] == K_OTHER;
}

static int keep_band(const gb_indicators *ind, size_t k)
{
    const size_t Z = ind->opt.mesh_order;
    return k + ind->nb4_h >= Z && k <= Z + ind->nb4_h;
}

/* central moments of x[n]: mean, m2, m4, m6, m8 (each the mean of (x - mean)^p) */
typedef struct moments {
    double mean, m2, m4, m6, m8;
} moments;

static moments central(const double *x, size_t n)
{
    moments m = { 0 };
    for (size_t i = 0; i < n; i++)
        m.mean += x[i];
    m.mean /= (double)n;
    for (size_t i = 0; i < n; i++) {
        const double d = x[i] - m.mean, d2 = d * d, d4 = d2 * d2;
        m.m2 += d2;
        m.m4 += d4;
        m.m6 += d4 * d2;
        m.m8 += d4 * d4;
    }
    m.m2 /= (double)n;
    m.m4 /= (double)n;
    m.m6 /= (double)n;
    m.m8 /= (double)n;
    return m;
}

/* a / b, NAN when the signal behind b holds nothing (its rms `sig_rms` below
 * EMPTY_RMS of the TSA's, `ref_rms`) */
static double ratio(double a, double b, double sig_rms, double ref_rms)
{
    if (!(sig_rms > EMPTY_RMS * ref_rms) || !(b > 0.0))
        return NAN;
    return a / b;
}

int gb_indicators_execute(gb_indicators *ind, const double *tsa, gb_indicator_values *out,
                          const gb_indicator_signals *sig)
{
    if (ind == NULL || tsa == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "indicators: NULL argument");
    const size_t S = ind->S, Z = ind->opt.mesh_order;
    for (size_t j = 0; j < S; j++)
        if (!isfinite(tsa[j]))
            return gb_error_set(GB_EDATA, "indicators: TSA sample %zu is %g", j, tsa[j]);
    memset(out, 0, sizeof *out);
    memcpy(ind->in, tsa, S * sizeof *tsa);
    fftw_execute(ind->fwd);

    /* the TSA itself */
    const moments mt = central(tsa, S);
    double lo = tsa[0], hi = tsa[0], peak = 0.0, ms = 0.0;
    for (size_t j = 0; j < S; j++) {
        lo = fmin(lo, tsa[j]);
        hi = fmax(hi, tsa[j]);
        peak = fmax(peak, fabs(tsa[j]));
        ms += tsa[j] * tsa[j];
    }
    const double rms = sqrt(ms / (double)S), sd = sqrt(mt.m2);
    out->rms = rms;
    out->peak_to_peak = hi - lo;
    out->crest_factor = rms > 0.0 ? peak / rms : NAN;
    out->kurtosis = ratio(mt.m4, mt.m2 * mt.m2, sd, rms);

    /* the spectrum: mesh harmonics (FM0, the energy ratio's regular signal by
     * Parseval), the first sidebands (SLF) and the SER's */
    double mesh_sum = 0.0, mesh_ms = 0.0;
    for (size_t k = Z; k <= ind->half; k += Z) {
        const double a = amplitude(ind, k);
        mesh_sum += a;
        mesh_ms += k == ind->half ? a * a : 0.5 * a * a;
    }
    out->mesh_harmonics = ind->harmonics;
    out->fm0 = ratio(hi - lo, mesh_sum, sqrt(mesh_ms), rms);
    out->sideband_level_factor = ratio(amplitude(ind, Z - 1) + amplitude(ind, Z + 1), sd, sd, rms);
    double side = 0.0;
    for (size_t i = 1; i <= ind->ser_n; i++)
        side += amplitude(ind, Z - i) + amplitude(ind, Z + i);
    const double az = amplitude(ind, Z);
    out->ser = ind->ser_n > 0 ? ratio(side, az, az, rms) : NAN;
    out->ser_sidebands = ind->ser_n;

    /* the signals; the residual's and the envelope's variances join the run */
    double *buf = ind->env_re;
    if (sig != NULL && sig->regular != NULL)
        synthesise(ind, keep_regular, 0, sig->regular);

    synthesise(ind, keep_residual, 0, buf);
    const moments mr = central(buf, S);
    if (sig != NULL && sig->residual != NULL)
        memcpy(sig->residual, buf, S * sizeof *buf);
    out->rms_residual = sqrt(mr.m2 + mr.mean * mr.mean);

    synthesise(ind, keep_difference, 0, buf);
    const moments md = central(buf, S);
    if (sig != NULL && sig->difference != NULL)
        memcpy(sig->difference, buf, S * sizeof *buf);
    const double sdd = sqrt(md.m2);
    out->rms_difference = sqrt(md.m2 + md.mean * md.mean);
    out->fm4 = ratio(md.m4, md.m2 * md.m2, sdd, rms);
    out->m6a = ratio(md.m6, md.m2 * md.m2 * md.m2, sdd, rms);
    out->m8a = ratio(md.m8, md.m2 * md.m2 * md.m2 * md.m2, sdd, rms);
    out->energy_ratio = ratio(out->rms_difference, sqrt(mesh_ms), sqrt(mesh_ms), rms);

    /* the envelope of the mesh band: |u + i H(u)| */
    synthesise(ind, keep_band, 0, buf);
    synthesise(ind, keep_band, 1, ind->in);   /* the forward plan's input is free now */
    for (size_t j = 0; j < S; j++)
        buf[j] = hypot(buf[j], ind->in[j]);
    const moments me = central(buf, S);
    if (sig != NULL && sig->envelope != NULL)
        memcpy(sig->envelope, buf, S * sizeof *buf);
    out->nb4_halfwidth = ind->nb4_h;

    ind->run++;
    ind->run_var_res += mr.m2;
    ind->run_var_env += me.m2;
    const double mean_vr = ind->run_var_res / (double)ind->run;
    const double mean_ve = ind->run_var_env / (double)ind->run;
    out->run_length = ind->run;
    out->na4 = ratio(mr.m4, mean_vr * mean_vr, sqrt(mr.m2), rms);
    out->nb4 = ratio(me.m4, mean_ve * mean_ve, sqrt(me.m2), rms);
    return GB_OK;
}
