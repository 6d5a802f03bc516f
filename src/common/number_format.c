/* Locale-independent number formatting (common/number_format.h): the text of a number
 * for the report's charts and pages and for the analysis' verdict texts alike, so
 * that no output byte depends on the C locale. Moved here from src/report/svg_axis.c
 * so that src/validate can word its findings without calling the report layer. */
#include "common/number_format.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

#define MINUS GB_UNICODE_MINUS

const double gb_pow10_exact[16] = {
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15
};

size_t gb_text_put(char *out, size_t cap, const char *src)
{
    if (cap == 0)
        return 0;
    size_t n = strlen(src);
    if (n >= cap)
        n = cap - 1;
    memcpy(out, src, n);
    out[n] = '\0';
    return n;
}

size_t gb_number_fixed(double v, int decimals, int trim, int unicode_minus, char *out, size_t cap)
{
    if (decimals < 0)
        decimals = 0;
    if (decimals > 15)
        decimals = 15;
    double scaled = v * gb_pow10_exact[decimals];
    if (!isfinite(scaled) || fabs(scaled) >= 9007199254740992.0) {
        gb_number_sig(v, 15, out, cap);
        return strlen(out);
    }
    long long q = llround(scaled);
    int neg = q < 0;
    unsigned long long a = neg ? (unsigned long long)(-q) : (unsigned long long)q;
    unsigned long long scale = (unsigned long long)gb_pow10_exact[decimals];
    char tmp[80];
    size_t k = 0;
    if (neg)
        k += (size_t)snprintf(tmp + k, sizeof tmp - k, "%s", unicode_minus ? MINUS : "-");
    k += (size_t)snprintf(tmp + k, sizeof tmp - k, "%llu", a / scale);
    if (decimals > 0) {
        char frac[24];
        snprintf(frac, sizeof frac, "%0*llu", decimals, a % scale);
        size_t fl = (size_t)decimals;
        if (trim)
            while (fl > 0 && frac[fl - 1] == '0')
                fl--;
        if (fl > 0)
            k += (size_t)snprintf(tmp + k, sizeof tmp - k, ".%.*s", (int)fl, frac);
    }
    return gb_text_put(out, cap, tmp);
}

char *gb_number_sig(double v, int sig, char *out, size_t cap)
{
    if (cap == 0)
        return out;
    if (sig < 1)
        sig = 1;
    if (sig > 15)
        sig = 15;
    if (isnan(v)) {
        gb_text_put(out, cap, "NaN");
        return out;
    }
    if (isinf(v)) {
        gb_text_put(out, cap, v > 0 ? "\xE2\x88\x9E" : MINUS "\xE2\x88\x9E");
        return out;
    }
    if (v == 0) {
        gb_text_put(out, cap, "0");
        return out;
    }
    double a = fabs(v);
    int e = (int)floor(log10(a));
    if (a >= 1e-3 && a < 1e6) {
        int d = sig - 1 - e;
        gb_number_fixed(v, d < 0 ? 0 : d, 1, 1, out, cap);
        return out;
    }
    double m = v / pow(10.0, e);
    /* Rounding may carry into the next decade: 9.9996e-5 with 4 digits is 1.000e-4. */
    double r = round(fabs(m) * gb_pow10_exact[sig - 1]) / gb_pow10_exact[sig - 1];
    if (r >= 10.0) {
        e += 1;
        m /= 10.0;
    }
    char mant[48], tmp[80];
    gb_number_fixed(m, sig - 1, 1, 1, mant, sizeof mant);
    snprintf(tmp, sizeof tmp, "%se%s%d", mant, e < 0 ? MINUS : "", e < 0 ? -e : e);
    gb_text_put(out, cap, tmp);
    return out;
}
