/* Axis ticks for the SVG charts: "nice" linear steps (1, 2 or 5 times a power of ten,
 * the count closest to the target), log decades, and tick labels formatted by this
 * code, not printf's %g, so that chart bytes never depend on the C locale. */
#include "report_internal.h"
#include "gearbench/error.h"
#include "common/number_format.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* labels are bounded by design (gb_ticks' 40 and 96 bytes): cutting a pathological one
 * short is the intended behaviour, so snprintf's truncation is not a warning here */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

#define MINUS GB_UNICODE_MINUS

char *gb_format_number(double v, int sig, char *out, size_t cap)
{
    return gb_number_sig(v, sig, out, cap);
}

/* Decimals needed to write multiples of step exactly (up to 10). */
static int decimals_for(double step)
{
    step = fabs(step);
    if (step == 0 || !isfinite(step))
        return 0;
    for (int d = 0; d < 10; d++) {
        double x = step * gb_pow10_exact[d];
        if (fabs(x - round(x)) <= 1e-6 * x)
            return d;
    }
    return 10;
}

static const char *si_prefix(int e3)
{
    static const char *const p[] = { "y", "z", "a", "f", "p", "n", "\xC2\xB5", "m", "",
                                     "k", "M", "G", "T", "P", "E", "Z", "Y" };
    return p[(e3 + 24) / 3];
}

static void with_unit(char *out, size_t cap, const char *num, const char *prefix, const char *unit)
{
    int has_unit = unit != NULL && unit[0] != '\0';
    if (prefix[0] == '\0' && !has_unit)
        gb_text_put(out, cap, num);
    else
        snprintf(out, cap, "%s %s%s", num, prefix, has_unit ? unit : "");
}

/* Label every tick with one common scale (so an axis reads 0, 0.5 n, 1 n, ... not a
 * mixture of prefixes); `step` is the tick spacing, 0 for log axes (each tick alone).
 * The explicit formats only: GB_TICKS_AUTO is labelled by label_auto. */
static void label_one(double v, double step, double maxabs, gb_tick_format fmt,
                      const char *unit, char *out, size_t cap)
{
    char num[96];
    double ref = step > 0 ? maxabs : fabs(v);
    if (v == 0) {
        /* plain axes keep their decimals (0.0, 0.2, ...); scaled ones read "0" */
        if (fmt == GB_TICKS_PLAIN && step > 0)
            gb_number_fixed(0, decimals_for(step), 0, 1, num, sizeof num);
        else
            snprintf(num, sizeof num, "0");
        with_unit(out, cap, num, "", unit);
        return;
    }
    int e = ref > 0 ? (int)floor(log10(ref) + 1e-12) : 0;
    if (fmt == GB_TICKS_SI) {
        int e3 = (int)floor(e / 3.0) * 3;
        if (e3 < -24 || e3 > 24) {
            fmt = GB_TICKS_SCI;
        } else {
            double sc = pow(10.0, e3);
            int d = step > 0 ? decimals_for(step / sc) : decimals_for(v / sc);
            gb_number_fixed(v / sc, d, step > 0 ? 0 : 1, 1, num, sizeof num);
            with_unit(out, cap, num, si_prefix(e3), unit);
            return;
        }
    }
    if (fmt == GB_TICKS_SCI) {
        double sc = pow(10.0, e);
        int d = step > 0 ? decimals_for(step / sc) : decimals_for(v / sc);
        char mant[48];
        gb_number_fixed(v / sc, d, step > 0 ? 0 : 1, 1, mant, sizeof mant);
        snprintf(num, sizeof num, "%se%s%d", mant, e < 0 ? MINUS : "", e < 0 ? -e : e);
        with_unit(out, cap, num, "", unit);
        return;
    }
    int d = step > 0 ? decimals_for(step) : decimals_for(v);
    gb_number_fixed(v, d, step > 0 ? 0 : 1, 1, num, sizeof num);
    with_unit(out, cap, num, "", unit);
}

/* ---- GB_TICKS_AUTO: short plain numbers, the scale (and offset) in the axis title ---- */

/* "10⁻³" for 10^e (UTF-8 superscripts). */
static void power_of_ten(int e, char *out, size_t cap)
{
    static const char *const sup[10] = { "\xE2\x81\xB0", "\xC2\xB9", "\xC2\xB2", "\xC2\xB3",
                                         "\xE2\x81\xB4", "\xE2\x81\xB5", "\xE2\x81\xB6",
                                         "\xE2\x81\xB7", "\xE2\x81\xB8", "\xE2\x81\xB9" };
    char digits[16], tmp[64];
    snprintf(digits, sizeof digits, "%d", e < 0 ? -e : e);
    size_t k = (size_t)snprintf(tmp, sizeof tmp, "10%s", e < 0 ? "\xE2\x81\xBB" : "");
    for (const char *p = digits; *p && k < sizeof tmp - 4; p++)
        k += (size_t)snprintf(tmp + k, sizeof tmp - k, "%s", sup[*p - '0']);
    gb_text_put(out, cap, tmp);
}

void gbr_pretty_unit(const char *unit, char *out, size_t cap)
{
    static const char *const sup[10] = { "\xE2\x81\xB0", "\xC2\xB9", "\xC2\xB2", "\xC2\xB3",
                                         "\xE2\x81\xB4", "\xE2\x81\xB5", "\xE2\x81\xB6",
                                         "\xE2\x81\xB7", "\xE2\x81\xB8", "\xE2\x81\xB9" };
    char tmp[128];
    size_t k = 0;
    if (unit == NULL)
        unit = "";
    for (const char *p = unit; *p && k + 8 < sizeof tmp; p++) {
        /* "^2", "^-1": superscripts (m/s^2 -> m/s²) */
        if (*p == '^' && (isdigit((unsigned char)p[1]) || (p[1] == '-' && isdigit((unsigned char)p[2])))) {
            p++;
            if (*p == '-') {
                k += (size_t)snprintf(tmp + k, sizeof tmp - k, "\xE2\x81\xBB");
                p++;
            }
            while (isdigit((unsigned char)*p) && k + 8 < sizeof tmp)
                k += (size_t)snprintf(tmp + k, sizeof tmp - k, "%s", sup[*p++ - '0']);
            p--;
            continue;
        }
        tmp[k++] = *p;
    }
    tmp[k] = '\0';
    gb_text_put(out, cap, tmp);
}

char *gb_format_unit(const char *unit, char *out, size_t cap)
{
    gbr_pretty_unit(unit, out, cap);
    return out;
}

/* Units that take an SI prefix in a title ("µm", "kN"); compound or already prefixed
 * units get a power of ten instead ("10⁻³ m/s²"). */
static int prefixable(const char *unit)
{
    static const char *const ok[] = { "m", "s", "N", "rad", "V", "A", "Hz", "Pa", "W", "J", "N m" };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
        if (strcmp(unit, ok[i]) == 0)
            return 1;
    return 0;
}

/* Engineering exponent (a multiple of 3) of a magnitude. */
static int eng_exp(double a)
{
    return a > 0 ? (int)floor(floor(log10(a) + 1e-12) / 3.0) * 3 : 0;
}

/* The axis title's part for scale `e`, offset `off` and unit: "(µm)", "(10⁻³ m/s²)",
 * "(×10⁻⁹)", "− 1200 rpm (10⁻³ rpm)", or "" for a plain unit-less axis. */
static void auto_title(int e, double off, const char *unit, char *out, size_t cap)
{
    char pu[64], scale[96], offs[96], p10[32];
    gbr_pretty_unit(unit, pu, sizeof pu);
    int has_unit = pu[0] != '\0';
    scale[0] = offs[0] = '\0';
    if (e == 0) {
        if (has_unit)
            snprintf(scale, sizeof scale, "(%s)", pu);
    } else if (has_unit && prefixable(unit) && e >= -24 && e <= 24 && e % 3 == 0) {
        snprintf(scale, sizeof scale, "(%s%s)", si_prefix(e), pu);
    } else {
        power_of_ten(e, p10, sizeof p10);
        if (has_unit)
            snprintf(scale, sizeof scale, "(%s %s)", p10, pu);
        else
            snprintf(scale, sizeof scale, "(\xC3\x97%s)", p10);
    }
    if (off != 0) {
        char o[48];
        gb_format_number(fabs(off), 15, o, sizeof o);
        snprintf(offs, sizeof offs, "%s %s%s%s", off > 0 ? MINUS : "+", o, has_unit ? " " : "",
                 has_unit ? pu : "");
    }
    snprintf(out, cap, "%s%s%s", offs, offs[0] && scale[0] ? " " : "", scale);
}

/* A plain label of x (already scaled): with the step's decimals, or, for a step that no
 * decimal writes exactly (1/3 of an order), four significant digits. */
static void plain_label(double x, double step, char *out, size_t cap)
{
    if (step > 0) {
        int d = decimals_for(step);
        double sd = step * gb_pow10_exact[d];
        if (d >= 7 || fabs(sd - round(sd)) > 1e-9 * sd) {
            if (fabs(x) < step * 1e-9)
                x = 0;
            gb_format_number(x, 4, out, cap);
            return;
        }
        gb_number_fixed(x, d, 0, 1, out, cap);
        return;
    }
    gb_number_fixed(x, decimals_for(x), 1, 1, out, cap);
}

/* Plain labels read well for magnitudes in [1e-2, 1e5) on linear axes. */
#define PLAIN_LO 1e-2
#define PLAIN_HI 1e5

static void label_auto(gb_ticks *t, const char *unit, int forced_exp)
{
    t->exponent = 0;
    t->offset = 0;
    t->title[0] = '\0';
    if (t->n == 0)
        return;
    if (t->step > 0) {
        double maxabs = 0;
        for (size_t i = 0; i < t->n; i++)
            maxabs = fmax(maxabs, fabs(t->value[i]));
        /* a tiny span beside large values (1000.001 .. 1000.003): labels relative to a
         * round offset, which the title states */
        if (maxabs / t->step >= 1e5 && t->n >= 2) {
            double span = t->value[t->n - 1] - t->value[0];
            double p = pow(10.0, ceil(log10(span)));
            double mid = 0.5 * (t->value[0] + t->value[t->n - 1]);
            t->offset = round(mid / p) * p;
            maxabs = 0;
            for (size_t i = 0; i < t->n; i++)
                maxabs = fmax(maxabs, fabs(t->value[i] - t->offset));
        }
        int e = 0;
        if (forced_exp != GB_EXPONENT_AUTO)
            e = forced_exp;
        else if (maxabs > 0 && !(maxabs >= PLAIN_LO && maxabs < PLAIN_HI))
            e = eng_exp(maxabs);
        t->exponent = e;
        double sc = pow(10.0, e);
        for (size_t i = 0; i < t->n; i++) {
            double x = (t->value[i] - t->offset) / sc;
            if (fabs(x) < t->step / sc * 1e-9)
                x = 0;
            plain_label(x, t->step / sc, t->label[i], sizeof t->label[i]);
        }
    } else {
        /* log: one scale when the scaled ticks all read as plain numbers in [1e-3, 1e5),
         * else each tick as a power of ten */
        double lo = t->value[0], hi = t->value[t->n - 1];
        int e = 0, found = 0;
        if (forced_exp != GB_EXPONENT_AUTO) {
            e = forced_exp;
            found = 1;
        } else {
            int cands[16], nc = 0;
            cands[nc++] = 0;
            for (int k = eng_exp(lo); k <= eng_exp(hi) && nc < 16; k += 3)
                if (k != 0)
                    cands[nc++] = k;
            for (int i = 0; i < nc && !found; i++) {
                double s = pow(10.0, cands[i]);
                if (lo / s >= 1e-3 * (1 - 1e-9) && hi / s < 1e5) {
                    e = cands[i];
                    found = 1;
                }
            }
        }
        if (found) {
            t->exponent = e;
            double sc = pow(10.0, e);
            for (size_t i = 0; i < t->n; i++)
                plain_label(t->value[i] / sc, 0, t->label[i], sizeof t->label[i]);
        } else {
            for (size_t i = 0; i < t->n; i++) {
                double v = t->value[i];
                int d = (int)floor(log10(v) + 1e-9);
                double m = v / pow(10.0, d);
                char p10[32], mant[32];
                power_of_ten(d, p10, sizeof p10);
                if (fabs(m - 1) < 1e-9)
                    gb_text_put(t->label[i], sizeof t->label[i], p10);
                else {
                    gb_number_fixed(m, decimals_for(m), 1, 1, mant, sizeof mant);
                    snprintf(t->label[i], sizeof t->label[i], "%s\xC3\x97%s", mant, p10);
                }
            }
        }
    }
    auto_title(t->exponent, t->offset, unit, t->title, sizeof t->title);
}

void gbr_label_ticks(gb_ticks *t, gb_tick_format fmt, const char *unit, int forced_exp)
{
    t->exponent = 0;
    t->offset = 0;
    t->title[0] = '\0';
    if (fmt == GB_TICKS_AUTO) {
        label_auto(t, unit, forced_exp);
        return;
    }
    double maxabs = 0;
    for (size_t i = 0; i < t->n; i++)
        if (fabs(t->value[i]) > maxabs)
            maxabs = fabs(t->value[i]);
    for (size_t i = 0; i < t->n; i++)
        label_one(t->value[i], t->step, maxabs, fmt, unit, t->label[i], sizeof t->label[i]);
}

static int check_format(gb_tick_format fmt)
{
    if ((int)fmt < GB_TICKS_AUTO || fmt > GB_TICKS_SCI)
        return gb_error_set(GB_EINVAL, "unknown tick format %d", (int)fmt);
    return GB_OK;
}

/* Tick index range [k0, k1] of the multiples of step in [lo, hi] (or covering it). */
static void tick_span(double lo, double hi, double step, int extend, double *k0, double *k1)
{
    const double eps = 1e-9;
    if (extend) {
        *k0 = floor(lo / step + eps);
        *k1 = ceil(hi / step - eps);
    } else {
        *k0 = ceil(lo / step - eps);
        *k1 = floor(hi / step + eps);
    }
}

int gb_ticks_linear(double lo, double hi, double step, size_t target, int extend,
                    gb_tick_format fmt, const char *unit, gb_ticks *out)
{
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "no output for the ticks");
    if (!isfinite(lo) || !isfinite(hi) || lo > hi)
        return gb_error_set(GB_EINVAL, "bad axis range [%g, %g]", lo, hi);
    if (!isfinite(step) || step < 0)
        return gb_error_set(GB_EINVAL, "bad tick step %g", step);
    if (target == 0)
        target = 6;
    if (target < 2 || target > 20)
        return gb_error_set(GB_EINVAL, "tick target %zu is not in [2, 20]", target);
    if (check_format(fmt) != GB_OK)
        return GB_EINVAL;
    double mag = fmax(fabs(lo), fabs(hi));
    if (hi - lo <= mag * 1e-12) {
        double mid = 0.5 * (lo + hi);
        double d = mid == 0 ? 1.0 : fabs(mid) / 10.0;
        lo = mid - d;
        hi = mid + d;
    }
    double span = hi - lo;
    if (!isfinite(span) || span < mag * 1e-12)
        return gb_error_set(GB_EINVAL, "axis range [%g, %g] cannot be ticked", lo, hi);
    double k0, k1;
    if (step == 0) {
        double raw = span / (double)(target - 1);
        int e = (int)floor(log10(raw));
        static const double mult[3] = { 1, 2, 5 };
        double best = 0, best_dist = INFINITY;
        for (int ex = e - 1; ex <= e + 1; ex++) {
            for (int m = 0; m < 3; m++) {
                double s = mult[m] * pow(10.0, ex);
                double a, b;
                tick_span(lo, hi, s, extend, &a, &b);
                double count = b - a + 1;
                if (count < 2 || count > GB_TICKS_MAX)
                    continue;
                /* the count nearest the target, and for a widened axis little
                 * wasted room (0..4 for data at 2 +- 0.2 is a bad axis) */
                double dist = fabs(count - (double)target);
                if (extend)
                    dist += 2.0 * (1.0 - span / ((b - a) * s));
                if (dist < best_dist - 1e-12 || (fabs(dist - best_dist) <= 1e-12 && s < best)) {
                    best = s;
                    best_dist = dist;
                }
            }
        }
        if (best == 0)
            return gb_error_set(GB_EINVAL, "axis range [%g, %g] cannot be ticked", lo, hi);
        step = best;
    }
    tick_span(lo, hi, step, extend, &k0, &k1);
    if (!(k1 - k0 + 1 <= GB_TICKS_MAX))
        return gb_error_set(GB_EINVAL, "tick step %g gives more than %d ticks on [%g, %g]",
                            step, GB_TICKS_MAX, lo, hi);
    if (k1 < k0)
        return gb_error_set(GB_EINVAL, "tick step %g leaves no tick on [%g, %g]", step, lo, hi);
    memset(out, 0, sizeof *out);
    out->step = step;
    out->lo = extend ? k0 * step : lo;
    out->hi = extend ? k1 * step : hi;
    out->n = (size_t)(k1 - k0 + 1);
    for (size_t i = 0; i < out->n; i++) {
        double v = (k0 + (double)i) * step;
        if (fabs(v) < step * 1e-9)
            v = 0;
        out->value[i] = v;
    }
    gbr_label_ticks(out, fmt, unit, GB_EXPONENT_AUTO);
    return GB_OK;
}

int gb_ticks_log(double lo, double hi, int extend, gb_tick_format fmt, const char *unit,
                 gb_ticks *out)
{
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "no output for the ticks");
    if (!isfinite(lo) || !isfinite(hi) || !(lo > 0) || lo > hi)
        return gb_error_set(GB_EINVAL, "bad log axis range [%g, %g]", lo, hi);
    if (check_format(fmt) != GB_OK)
        return GB_EINVAL;
    if (hi / lo < 1.0001) {
        lo /= 2;
        hi *= 2;
    }
    int d0 = (int)floor(log10(lo) + 1e-9);
    int d1 = (int)ceil(log10(hi) - 1e-9);
    if (d0 < -320 || d1 > 310)
        return gb_error_set(GB_EINVAL, "bad log axis range [%g, %g]", lo, hi);
    if (extend) {
        lo = pow(10.0, d0);
        hi = pow(10.0, d1);
        if (d1 == d0)
            hi = pow(10.0, d1 + 1);
    }
    memset(out, 0, sizeof *out);
    out->lo = lo;
    out->hi = hi;
    static const double sets[3][9] = { { 1 }, { 1, 2, 5 }, { 1, 2, 3, 4, 5, 6, 7, 8, 9 } };
    static const int set_n[3] = { 1, 3, 9 };
    int first = log10(hi / lo) <= 2.0001 ? 1 : 0;
    for (int s = first; s < 3; s++) {
        /* Thin whole decades (every k-th) so that at most 12 labels remain. */
        int decades = d1 - d0 + 1;
        int k = 1;
        if (s == 0)
            while ((decades + k - 1) / k > 12)
                k++;
        out->n = 0;
        for (int d = d0 - 1; d <= d1 && out->n < GB_TICKS_MAX; d++) {
            if (s == 0 && ((d % k) + k) % k != 0)
                continue;
            for (int m = 0; m < set_n[s] && out->n < GB_TICKS_MAX; m++) {
                double v = sets[s][m] * pow(10.0, d);
                if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9))
                    out->value[out->n++] = v;
            }
        }
        if (out->n >= 2)
            break;
    }
    if (out->n < 2) {
        out->n = 2;
        out->value[0] = lo;
        out->value[1] = hi;
    }
    out->step = 0;
    gbr_label_ticks(out, fmt, unit, GB_EXPONENT_AUTO);
    return GB_OK;
}

int gbr_coord(gb_buf *b, double v)
{
    if (!(v > -1e6))
        v = -1e6;
    if (!(v < 1e6))
        v = 1e6;
    char num[48];
    gb_number_fixed(v, 2, 1, 0, num, sizeof num);
    return gb_buf_append(b, num);
}

int gbr_attr(gb_buf *b, const char *name, double v)
{
    gb_buf_printf(b, " %s=\"", name);
    gbr_coord(b, v);
    return gb_buf_append(b, "\"");
}

int gbr_valid_id(const char *id)
{
    if (id == NULL)
        return 0;
    size_t n = 0;
    for (const char *p = id; *p; p++, n++) {
        char c = *p;
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')
                 || c == '_' || c == '-';
        if (!ok || n >= 64)
            return 0;
    }
    return n >= 1;
}

size_t gbr_utf8_len(const char *s)
{
    size_t n = 0;
    if (s == NULL)
        return 0;
    for (; *s; s++)
        n += ((unsigned char)*s & 0xC0) != 0x80;
    return n;
}
