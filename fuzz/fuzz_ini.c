/* libFuzzer harness for the INI readers: the parameter file (gb_params_load,
 * docs/model.md), the campaign file (gb_campaign_load, docs/validate.md) and a --set
 * assignment (gb_params_set) taken from the input's first line. Any result is fine
 * except a crash, a leak or a hang. The input file lives in a temporary folder, so a
 * campaign's relative `params =` or recordings resolve to files that mostly do not
 * exist: that exercises the error paths. Built only with clang and -DGB_FUZZ=ON;
 * seeds in fuzz/corpus/ini/. */
#include "gearbench/error.h"
#include "gearbench/model.h"
#include "gearbench/validate.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[64], path[96];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (dir[0] == '\0') {
        snprintf(dir, sizeof dir, "/tmp/gbfuzz-ini.%ld.XXXXXX", (long)getpid());
        if (mkdtemp(dir) == NULL)
            return 0;
        snprintf(path, sizeof path, "%s/input.ini", dir);
    }
    FILE *fp = fopen(path, "wb");
    if (fp == NULL)
        return 0;
    if (size > 0 && fwrite(data, 1, size, fp) != size) {
        fclose(fp);
        return 0;
    }
    if (fclose(fp) != 0)
        return 0;

    gb_params p;
    gb_params_init(&p);
    if (gb_params_load(&p, path) == GB_OK)
        (void)gb_params_validate(&p);

    gb_campaign_destroy(gb_campaign_load(path));

    char line[512];
    size_t n = 0;
    while (n < size && n < sizeof line - 1 && data[n] != '\n' && data[n] != '\0') {
        line[n] = (char)data[n];
        n++;
    }
    line[n] = '\0';
    gb_params_init(&p);
    (void)gb_params_set(&p, line);
    gb_error_clear();
    return 0;
}
