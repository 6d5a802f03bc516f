/* Locale-independent number text (not public; src/common/number_format.c), shared by
 * the report layer (gb_format_number in gearbench/report.h is gb_number_sig) and by
 * the analysis' verdict texts in src/validate. */
#ifndef GB_COMMON_NUMBER_FORMAT_H
#define GB_COMMON_NUMBER_FORMAT_H

#include <stddef.h>

/* U+2212, the typographic minus, in UTF-8 */
#define GB_UNICODE_MINUS "\xE2\x88\x92"

/* 10^0 .. 10^15, exact */
extern const double gb_pow10_exact[16];

/* Copy src into out[cap], truncating, always NUL-terminated when cap > 0; returns the
 * length written. */
size_t gb_text_put(char *out, size_t cap, const char *src);

/* A number with `sig` (1..15) significant digits, locale-independent: plain in
 * [1e-3, 1e6), else "1.235e−9"; NaN -> "NaN", infinities "∞"/"−∞". Writes at most cap
 * bytes (truncating, always NUL-terminated when cap > 0); returns out. */
char *gb_number_sig(double v, int sig, char *out, size_t cap);
/* v with `decimals` (0..15) digits after the point, rounded half away from zero,
 * trailing zeros kept unless trim != 0; minus as U+2212 when unicode_minus != 0, else
 * '-'. Negative zero prints as 0. Returns the number of bytes written (< cap). Falls
 * back to gb_number_sig when |v| * 10^decimals does not fit in 53 bits. */
size_t gb_number_fixed(double v, int decimals, int trim, int unicode_minus, char *out, size_t cap);

#endif
