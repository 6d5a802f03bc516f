/* libFuzzer harness for the CSV recording reader (docs/io.md, "CSV"): the input bytes
 * become a file read forced as CSV (the content detection would keep most inputs
 * away from it), whole, then once more with only its first channel selected by name.
 * Any result is fine except a crash, a leak, a hang, a failure without code and
 * message, or a channel that does not hold the samples it claims. fuzz_recording
 * reaches the same reader among the others; this one starts from CSV seeds only.
 * Built only with clang and -DGB_FUZZ=ON; seeds in fuzz/corpus/csv/, crashes kept in
 * fuzz/regressions/csv/ (docs/fuzzing.md). */
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "fuzz_common.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size);
    if (path == NULL)
        return 0;
    gb_read_options o = { .format = GB_FORMAT_CSV };
    gb_recording *rec = gb_recording_read(path, &o);
    if (rec == NULL) {
        fuzz_check_failure();
        return 0;
    }
    fuzz_touch(rec);
    if (gb_recording_count(rec) > 0) {
        gb_channel c;
        gb_recording_channel(rec, 0, &c);
        char name[256];
        snprintf(name, sizeof name, "%s", c.name);
        const char *names[1] = { name };
        gb_read_options one = { .format = GB_FORMAT_CSV, .channels = names, .n_channels = 1 };
        gb_recording *sub = gb_recording_read(path, &one);
        if (sub == NULL)
            fuzz_check_failure();
        else if (gb_recording_count(sub) != 1)
            abort();
        gb_recording_destroy(sub);
    }
    gb_recording_destroy(rec);
    gb_error_clear();
    return 0;
}
