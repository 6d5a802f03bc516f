/* libFuzzer harness for the MATLAB subsystem reader (src/io/mat_subsystem.c, docs/io.md
 * "MAT files"): the input bytes are a subsystem (the data of a MAT v5 file's uint8
 * subsystem variable), decoded straight, without a file around them, so that every input
 * reaches the element reader. Any result is fine except a crash, a leak, a read outside
 * the bytes (ASan), a failure without a code and message, or a table whose arrays do not
 * have the lengths it claims. Built only with clang and -DGB_FUZZ=ON; seeds in
 * fuzz/corpus/mat_subsystem/. */
#include "gearbench/error.h"
#include "io/mat_subsystem.h"

#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    gb_mat_table *t = NULL;
    size_t n = 0;
    gb_error_clear();
    int rc = gb_mat_timetables(data, size, 64u << 20, &t, &n);
    if (rc != GB_OK) {
        if (gb_error_code() == GB_OK || gb_error_message()[0] == '\0' || t != NULL || n != 0)
            abort();
        return 0;
    }
    double sum = 0.0;
    for (size_t k = 0; k < n; k++) {
        if (t[k].n_vars == 0 || t[k].rows == 0)
            abort();
        for (size_t v = 0; v < t[k].n_vars; v++) {
            if (t[k].names[v] == NULL || t[k].names[v][0] == '\0' || t[k].units[v] == NULL)
                abort();
            for (size_t i = 0; i < t[k].rows; i++)
                sum += t[k].data[v][i];
        }
    }
    gb_mat_tables_free(t, n);
    return sum != sum ? 0 : 0;   /* every value read (NaN is fine) */
}
