/* libFuzzer harness for the recording readers (docs/io.md): the input bytes
 * become a file that gb_recording_read opens with detection by content, then once
 * more forced through the CSV parser (whose detection would otherwise keep most
 * inputs away from it). Any result is fine except a crash, a leak, a hang or an
 * allocation the file's size cannot justify, and every HDF5 object must be closed
 * after each read. Built only with clang and -DGB_FUZZ=ON; seeds in
 * fuzz/corpus/recording/. HDF5 1.10.8 itself leaks a few hundred bytes on some
 * corrupt object headers (reproduced without gearbench): run with
 * LSAN_OPTIONS=suppressions=fuzz/lsan_libraries.supp, see docs/io.md. */
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "fuzz_common.h"

/* Only for H5Fget_obj_count: the library keeps HDF5's include folder private. */
#include <hdf5/serial/hdf5.h>

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size);
    if (path == NULL)
        return 0;
    gb_recording *rec = gb_recording_read(path, NULL);
    if (rec != NULL) {
        fuzz_touch(rec);
        gb_recording_destroy(rec);
    } else {
        fuzz_check_failure();
    }
    /* Whatever failed, the reader closed what it opened. */
    if (H5Fget_obj_count((hid_t)H5F_OBJ_ALL, H5F_OBJ_ALL) != 0)
        abort();
    gb_read_options csv = { .format = GB_FORMAT_CSV };
    gb_recording_destroy(gb_recording_read(path, &csv));
    return 0;
}
