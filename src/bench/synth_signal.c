/* The building blocks of the synthetic bench (gearbench/synth.h): a seeded PRNG
 * (xoshiro256** with splitmix64 seeding, never rand()), the housing path from bearing
 * force to acceleration (mass line plus resonances, AC coupling; bilinear transform),
 * zebra tapes with a butt joint and printing errors (docs/tach.md), and ADC quantisation. */
#include "gearbench/synth.h"

#include "gearbench/error.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- PRNG ------------------------------------------------------------------------------ */

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

void gb_rng_seed(gb_rng *r, uint64_t seed, uint64_t stream)
{
    /* two splitmix rounds keep nearby (seed, stream) pairs far apart */
    uint64_t x = seed;
    uint64_t a = splitmix64(&x);
    uint64_t y = stream ^ 0x6a09e667f3bcc909ULL;
    uint64_t b = splitmix64(&y);
    uint64_t z = a ^ rotl(b, 17);
    for (int i = 0; i < 4; i++)
        r->s[i] = splitmix64(&z);
    if ((r->s[0] | r->s[1] | r->s[2] | r->s[3]) == 0)
        r->s[0] = 1;
    r->has_spare = 0;
    r->spare = 0.0;
}

uint64_t gb_rng_u64(gb_rng *r)
{
    uint64_t *s = r->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double gb_rng_uniform(gb_rng *r)
{
    return (double)(gb_rng_u64(r) >> 11) * 0x1.0p-53;
}

double gb_rng_normal(gb_rng *r)
{
    if (r->has_spare) {
        r->has_spare = 0;
        return r->spare;
    }
    double u, v, s;
    do {
        u = 2.0 * gb_rng_uniform(r) - 1.0;
        v = 2.0 * gb_rng_uniform(r) - 1.0;
        s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    double f = sqrt(-2.0 * log(s) / s);
    r->spare = v * f;
    r->has_spare = 1;
    return u * f;
}

/* ---- housing path ------------------------------------------------------------------- */

/* y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x, transposed direct form II */
typedef struct biquad {
    double b0, b1, b2, a1, a2;
    double s1, s2;
} biquad;

struct gb_housing {
    double fs;
    double inv_mass;
    size_t n_modes;
    biquad mode[GB_HOUSING_MAX_MODES];
    int has_hp;
    biquad hp;
};

static double bq_step(biquad *q, double x)
{
    double y = q->b0 * x + q->s1;
    q->s1 = q->b1 * x - q->a1 * y + q->s2;
    q->s2 = q->b2 * x - q->a2 * y;
    return y;
}

/* the state a constant input x has settled to */
static void bq_settle(biquad *q, double x)
{
    double y = (q->b0 + q->b1 + q->b2) / (1.0 + q->a1 + q->a2) * x;
    q->s2 = q->b2 * x - q->a2 * y;
    q->s1 = q->b1 * x - q->a1 * y + q->s2;
}

static void bq_response(const biquad *q, double w, double *re, double *im)
{
    /* z^-1 = e^{-jw} */
    double c1 = cos(w), s1 = -sin(w), c2 = cos(2.0 * w), s2 = -sin(2.0 * w);
    double nr = q->b0 + q->b1 * c1 + q->b2 * c2, ni = q->b1 * s1 + q->b2 * s2;
    double dr = 1.0 + q->a1 * c1 + q->a2 * c2, di = q->a1 * s1 + q->a2 * s2;
    double d = dr * dr + di * di;
    *re = (nr * dr + ni * di) / d;
    *im = (ni * dr - nr * di) / d;
}

/* fs = INFINITY checks the options alone (the analogue response) */
static int check_options(const gb_housing_options *opt, double fs)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "housing: no options");
    if (!(fs > 0.0) || isnan(fs))
        return gb_error_set(GB_EINVAL, "housing: sample rate %g Hz is not positive", fs);
    if (!(opt->effective_mass_kg > 0.0) || !isfinite(opt->effective_mass_kg))
        return gb_error_set(GB_EINVAL, "housing: effective mass %g kg is not positive",
                            opt->effective_mass_kg);
    if (opt->n_modes > GB_HOUSING_MAX_MODES)
        return gb_error_set(GB_EINVAL, "housing: %zu modes (at most %d)", opt->n_modes,
                            GB_HOUSING_MAX_MODES);
    for (size_t i = 0; i < opt->n_modes; i++) {
        const gb_housing_mode *m = &opt->modes[i];
        if (!(m->frequency_Hz > 0.0 && m->frequency_Hz < 0.5 * fs))
            return gb_error_set(GB_EINVAL, "housing: mode %zu frequency %g Hz is not in (0, %g)",
                                i, m->frequency_Hz, 0.5 * fs);
        if (!(m->damping_ratio > 0.0 && m->damping_ratio < 1.0))
            return gb_error_set(GB_EINVAL, "housing: mode %zu damping ratio %g is not in (0, 1)",
                                i, m->damping_ratio);
        if (!(m->modal_mass_kg > 0.0) || !isfinite(m->modal_mass_kg))
            return gb_error_set(GB_EINVAL, "housing: mode %zu modal mass %g kg is not positive",
                                i, m->modal_mass_kg);
    }
    if (!(opt->highpass_Hz >= 0.0 && opt->highpass_Hz < 0.5 * fs))
        return gb_error_set(GB_EINVAL, "housing: high-pass %g Hz is not in [0, %g)",
                            opt->highpass_Hz, 0.5 * fs);
    return GB_OK;
}

gb_housing *gb_housing_create(const gb_housing_options *opt, double fs)
{
    if (check_options(opt, fs) != GB_OK)
        return NULL;
    gb_housing *h = calloc(1, sizeof *h);
    if (h == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    h->fs = fs;
    h->inv_mass = 1.0 / opt->effective_mass_kg;
    h->n_modes = opt->n_modes;
    for (size_t i = 0; i < opt->n_modes; i++) {
        /* (1/m_r) * -s^2 / (s^2 + 2 zeta w_r s + w_r^2), s = K (1 - z^-1) / (1 + z^-1) with
         * K pre-warped so that the digital resonance sits at w_r */
        const gb_housing_mode *m = &opt->modes[i];
        double wr = 2.0 * M_PI * m->frequency_Hz, K = wr / tan(wr / (2.0 * fs));
        double K2 = K * K, zw = 2.0 * m->damping_ratio * wr * K, w2 = wr * wr;
        double d0 = K2 + zw + w2, d1 = 2.0 * (w2 - K2), d2 = K2 - zw + w2;
        double g = -1.0 / (m->modal_mass_kg * d0);
        biquad *q = &h->mode[i];
        q->b0 = g * K2;
        q->b1 = -2.0 * g * K2;
        q->b2 = g * K2;
        q->a1 = d1 / d0;
        q->a2 = d2 / d0;
    }
    if (opt->highpass_Hz > 0.0) {
        /* s / (s + w_c), pre-warped at w_c */
        double wc = 2.0 * M_PI * opt->highpass_Hz, K = wc / tan(wc / (2.0 * fs));
        h->has_hp = 1;
        h->hp.b0 = K / (K + wc);
        h->hp.b1 = -K / (K + wc);
        h->hp.b2 = 0.0;
        h->hp.a1 = (wc - K) / (K + wc);
        h->hp.a2 = 0.0;
    }
    return h;
}

void gb_housing_destroy(gb_housing *h)
{
    free(h);
}

int gb_housing_execute(gb_housing *h, const double *force, double *acc, size_t n)
{
    if (h == NULL || (n > 0 && (force == NULL || acc == NULL)))
        return gb_error_set(GB_EINVAL, "housing: NULL argument");
    for (size_t i = 0; i < n; i++)
        if (!isfinite(force[i]))
            return gb_error_set(GB_EDATA, "housing: force sample %zu is not finite", i);
    if (n == 0)
        return GB_OK;
    /* Start settled on the record's mean: the record is a window of a stationary
     * signal, and an AC-coupled filter that has been on for a while holds the recent
     * mean in its state. Settling on force[0] instead would start a 1 Hz high-pass
     * transient of the fluctuation at t = 0 (0.1 N of motor ripple: 0.1 m/s^2 decaying
     * over 0.16 s), which no TSA removes. */
    double x0 = 0.0;
    for (size_t i = 0; i < n; i++)
        x0 += force[i];
    x0 /= (double)n;
    for (size_t r = 0; r < h->n_modes; r++)
        bq_settle(&h->mode[r], x0);
    if (h->has_hp) {
        /* the high-pass sees the mass line plus the modes, whose settled output is 0 */
        bq_settle(&h->hp, x0 * h->inv_mass);
    }
    for (size_t i = 0; i < n; i++) {
        double x = force[i];
        double y = x * h->inv_mass;
        for (size_t r = 0; r < h->n_modes; r++)
            y += bq_step(&h->mode[r], x);
        if (h->has_hp)
            y = bq_step(&h->hp, y);
        acc[i] = y;
    }
    return GB_OK;
}

int gb_housing_response(const gb_housing *h, double f, double *re, double *im)
{
    if (h == NULL || re == NULL || im == NULL)
        return gb_error_set(GB_EINVAL, "housing: NULL argument");
    if (!(f >= 0.0 && f <= 0.5 * h->fs))
        return gb_error_set(GB_EINVAL, "housing: frequency %g Hz is not in [0, %g]", f, 0.5 * h->fs);
    double w = 2.0 * M_PI * f / h->fs, ar = h->inv_mass, ai = 0.0;
    for (size_t r = 0; r < h->n_modes; r++) {
        double mr, mi;
        bq_response(&h->mode[r], w, &mr, &mi);
        ar += mr;
        ai += mi;
    }
    if (h->has_hp) {
        double hr, hi;
        bq_response(&h->hp, w, &hr, &hi);
        double tr = ar * hr - ai * hi, ti = ar * hi + ai * hr;
        ar = tr;
        ai = ti;
    }
    *re = ar;
    *im = ai;
    return GB_OK;
}

int gb_housing_options_response(const gb_housing_options *opt, double f, double *re, double *im)
{
    if (re == NULL || im == NULL)
        return gb_error_set(GB_EINVAL, "housing: NULL argument");
    /* the options' ranges, without a sample rate */
    if (check_options(opt, INFINITY) != GB_OK)
        return gb_error_code();
    if (!(f >= 0.0) || !isfinite(f))
        return gb_error_set(GB_EINVAL, "housing: frequency %g Hz is not >= 0", f);
    double w = 2.0 * M_PI * f, ar = 1.0 / opt->effective_mass_kg, ai = 0.0;
    for (size_t r = 0; r < opt->n_modes; r++) {
        const gb_housing_mode *m = &opt->modes[r];
        double wr = 2.0 * M_PI * m->frequency_Hz;
        double dr = wr * wr - w * w, di = 2.0 * m->damping_ratio * wr * w, d = dr * dr + di * di;
        double g = w * w / m->modal_mass_kg;
        ar += g * dr / d;
        ai += -g * di / d;
    }
    if (opt->highpass_Hz > 0.0) {
        /* j f / (f_c + j f) = (f^2 + j f f_c) / (f_c^2 + f^2) */
        double fc = opt->highpass_Hz, d = fc * fc + f * f;
        double hr = f * f / d, hi = f * fc / d;
        double tr = ar * hr - ai * hi, ti = ar * hi + ai * hr;
        ar = tr;
        ai = ti;
    }
    *re = ar;
    *im = ai;
    return GB_OK;
}

/* ---- tapes ------------------------------------------------------------------------------ */

int gb_tape_synth_angles(int ppr, const gb_tape_errors *e, gb_rng *rng, double *angles)
{
    if (ppr < 2 || ppr > 1000000 || e == NULL || rng == NULL || angles == NULL)
        return gb_error_set(GB_EINVAL, "tape: ppr %d not in [2, 1000000] or a NULL argument", ppr);
    if (!(e->joint_fraction >= 0.0 && e->joint_fraction < 0.5))
        return gb_error_set(GB_EINVAL, "tape: joint fraction %g is not in [0, 0.5)", e->joint_fraction);
    if (!(e->print_sigma >= 0.0 && e->print_sigma < 0.05))
        return gb_error_set(GB_EINVAL, "tape: printing error %g is not in [0, 0.05)", e->print_sigma);
    /* ppr - 1 stripes of the printed pitch and the joint stripe, joint_fraction short,
     * close the circumference */
    double pitch = 2.0 * M_PI / ((double)ppr - e->joint_fraction);
    double e0 = 0.0;
    for (int k = 0; k < ppr; k++) {
        double g = gb_rng_normal(rng);
        if (g > 3.0)
            g = 3.0;
        if (g < -3.0)
            g = -3.0;
        double err = g * e->print_sigma * pitch;
        if (k == 0)
            e0 = err;
        angles[k] = (double)k * pitch + err - e0;
    }
    /* 3 sigma < 0.15 pitch, and the joint stripe keeps half a pitch: always increasing */
    for (int k = 1; k < ppr; k++)
        if (!(angles[k] > angles[k - 1]))
            return gb_error_set(GB_EINVAL, "tape: stripe %d is not after stripe %d", k, k - 1);
    if (!(angles[ppr - 1] < 2.0 * M_PI))
        return gb_error_set(GB_EINVAL, "tape: the stripes span more than a revolution");
    return GB_OK;
}

/* ---- ADC ---------------------------------------------------------------------------------- */

int gb_adc_quantize(double *x, size_t n, double full_scale, int bits, size_t *clipped)
{
    if ((n > 0 && x == NULL) || bits < 2 || bits > 32 || !(full_scale > 0.0) || !isfinite(full_scale))
        return gb_error_set(GB_EINVAL, "adc: %d bits over +-%g is not a converter", bits, full_scale);
    double lsb = ldexp(full_scale, -(bits - 1));
    double top = ldexp(1.0, bits - 1);   /* codes in [-top, top - 1] */
    size_t nclip = 0;
    for (size_t i = 0; i < n; i++) {
        if (isnan(x[i]))
            continue;
        double code = nearbyint(x[i] / lsb);
        if (code > top - 1.0) {
            code = top - 1.0;
            nclip++;
        } else if (code < -top) {
            code = -top;
            nclip++;
        }
        x[i] = code * lsb;
    }
    if (clipped != NULL)
        *clipped = nclip;
    return GB_OK;
}
