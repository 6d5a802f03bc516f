/* libFuzzer harness for the speed and torque law files (docs/model.md "Speed and torque
 * laws"): the input bytes become a file read as a speed law and as a torque law
 * (gb_law_create, src/model/law.c). A law that loads is evaluated before, inside and
 * after its points: every value must be finite and within its kind's range, the slope
 * finite, and a speed law's integral increasing (every speed > 0). Any result is fine
 * except a crash, a leak, a hang or a failure without code and message. Seeds in
 * fuzz/corpus/law/, crashes kept in fuzz/regressions/law/ (docs/fuzzing.md). */
#include "gearbench/error.h"
#include "gearbench/model.h"
#include "fuzz_common.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

static void check_law(const gb_law *L, gb_law_kind kind)
{
    const double *t, *v;
    size_t n = gb_law_points(L, &t, &v);
    if (n < 2)
        abort();
    const double t0 = t[0], t1 = t[n - 1], span = t1 - t0;
    double prev = -INFINITY;
    for (int i = -4; i <= 36; i++) {
        double x = t0 + span * i / 32.0;
        double y = gb_law_value(L, x), s = gb_law_slope(L, x), I = gb_law_integral(L, t0, x);
        if (!isfinite(y) || !isfinite(s) || isnan(I))
            abort();
        if (kind == GB_LAW_SPEED && !(y > 0.0 && y <= 30000.0))
            abort();
        if (kind == GB_LAW_TORQUE && !(y >= -1e6 && y <= 1e6))
            abort();
        if (kind == GB_LAW_SPEED && isfinite(I) && I < prev)
            abort();
        prev = I;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size);
    if (path == NULL)
        return 0;
    for (int k = 0; k < 2; k++) {
        gb_law_kind kind = k ? GB_LAW_TORQUE : GB_LAW_SPEED;
        gb_law *L = gb_law_create(kind, path);
        if (L != NULL) {
            check_law(L, kind);
            gb_law_destroy(L);
        } else {
            fuzz_check_failure();
        }
    }
    gb_error_clear();
    return 0;
}
