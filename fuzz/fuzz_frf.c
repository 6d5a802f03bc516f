/* libFuzzer harness for the housing FRF reader (docs/validate.md, "The housing path:
 * [housing]"): the input bytes are parsed from memory (gb_housing_frf_parse) and, when
 * they hold an FRF, it is evaluated at its lines, between them and outside them. Any
 * result is fine except a crash, a leak, a hang, a failure without code and message, a
 * value that is not finite inside the lines or an evaluation accepted outside them.
 * Built only with clang and -DGB_FUZZ=ON; seeds in fuzz/corpus/frf/, crashes kept in
 * fuzz/regressions/frf/ (docs/fuzzing.md). */
#include "gearbench/error.h"
#include "gearbench/validate.h"
#include "fuzz_common.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gb_housing_frf *h = gb_housing_frf_parse((const char *)data, size, "fuzz.csv");
    if (h == NULL) {
        fuzz_check_failure();
        return 0;
    }
    double lo, hi, re, im;
    size_t n = gb_housing_frf_lines(h, &lo, &hi);
    if (n < 2 || !(lo < hi) || !isfinite(lo) || !isfinite(hi))
        abort();
    for (int k = 0; k <= 64; k++) {
        double f = lo + (hi - lo) * k / 64.0;
        if (f > hi)
            f = hi;
        if (gb_housing_frf_eval(h, f, &re, &im) != GB_OK || !isfinite(re) || !isfinite(im))
            abort();
    }
    if (gb_housing_frf_eval(h, nextafter(lo, -INFINITY), &re, &im) != GB_EINVAL ||
        gb_housing_frf_eval(h, nextafter(hi, INFINITY), &re, &im) != GB_EINVAL)
        abort();
    gb_housing_frf_destroy(h);
    gb_error_clear();
    return 0;
}
