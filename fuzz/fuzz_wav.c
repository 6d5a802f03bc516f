/* libFuzzer harness for the audio-file reader (libsndfile: WAV, RF64, W64, FLAC, ...;
 * docs/io.md): the input bytes become a file read forced through the sndfile driver,
 * whole. Any result is fine except a crash, a leak, a hang, a failure without code
 * and message, or a channel that does not hold the samples it claims. fuzz_recording
 * reaches the same reader through detection; this one starts from audio seeds only.
 * Built only with clang and -DGB_FUZZ=ON; seeds in fuzz/corpus/wav/, crashes kept in
 * fuzz/regressions/wav/ (docs/fuzzing.md). */
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "fuzz_common.h"

#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size);
    if (path == NULL)
        return 0;
    gb_read_options o = { .format = GB_FORMAT_SNDFILE };
    gb_recording *rec = gb_recording_read(path, &o);
    if (rec == NULL) {
        fuzz_check_failure();
        return 0;
    }
    fuzz_touch(rec);
    gb_recording_destroy(rec);
    gb_error_clear();
    return 0;
}
