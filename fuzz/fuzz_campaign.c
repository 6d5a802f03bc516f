/* libFuzzer harness for the campaign file (docs/validate.md): the input bytes become
 * `campaign.ini` in a temporary folder that also holds a valid parameter file
 * (`params.ini`, constant mesh stiffness) and a small CSV recording (`bench.csv`), so
 * that a campaign naming them gets past the file look-ups into the checks of every
 * key, test and pair. A campaign that loads is checked for its inputs, given the
 * --set assignment of its first line and narrowed to its first test. Any result is
 * fine except a crash, a leak, a hang or a failure without code and message. Built
 * only with clang and -DGB_FUZZ=ON; seeds in fuzz/corpus/campaign/, crashes kept in
 * fuzz/regressions/campaign/ (docs/fuzzing.md). fuzz_ini reaches the same parser with
 * no files beside it. */
#include "gearbench/error.h"
#include "gearbench/validate.h"
#include "fuzz_common.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[64], path[96];

static int write_text(const char *name, const char *text)
{
    char p[128];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *fp = fopen(p, "w");
    if (fp == NULL)
        return -1;
    fputs(text, fp);
    return fclose(fp);
}

static int setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/gbfuzz-campaign.%ld.XXXXXX", (long)getpid());
    if (mkdtemp(dir) == NULL)
        return -1;
    snprintf(path, sizeof path, "%s/campaign.ini", dir);
    if (write_text("params.ini", "[stiffness]\nmesh_constant_N_per_m = 2e8\n"
                                 "[simulation]\nduration_s = 0.1\n") != 0)
        return -1;
    char csv[4096];
    size_t off = (size_t)snprintf(csv, sizeof csv,
                                  "# gearbench-recording csv, version 1\n# sample_rate_hz = 1000\n"
                                  "# ppr tach_worm = 2\n# meta torque_Nm = 4\n"
                                  "time_s,tach_worm,tach_gear,acc\n");
    for (int i = 0; i < 40 && off < sizeof csv; i++)
        off += (size_t)snprintf(csv + off, sizeof csv - off, "%g,%d,%d,%g\n", i * 1e-3, i % 4 < 2,
                                i % 8 < 4, 0.01 * i);
    return write_text("bench.csv", csv);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (dir[0] == '\0' && setup() != 0)
        return 0;
    FILE *fp = fopen(path, "wb");
    if (fp == NULL)
        return 0;
    if (size > 0 && fwrite(data, 1, size, fp) != size) {
        fclose(fp);
        return 0;
    }
    if (fclose(fp) != 0)
        return 0;
    gb_campaign *c = gb_campaign_load(path);
    if (c == NULL) {
        fuzz_check_failure();
        return 0;
    }
    if (gb_campaign_check_inputs(c) != GB_OK)
        fuzz_check_failure();
    char line[512];
    size_t n = 0;
    while (n < size && n < sizeof line - 1 && data[n] != '\n' && data[n] != '\0') {
        line[n] = (char)data[n];
        n++;
    }
    line[n] = '\0';
    if (gb_campaign_set(c, line) != GB_OK)
        fuzz_check_failure();
    if (c->n_tests > 0) {
        const char *names[1] = { c->tests[0].name };
        if (gb_campaign_select(c, names, 1) != GB_OK || c->n_tests != 1)
            abort();
    }
    gb_campaign_destroy(c);
    gb_error_clear();
    return 0;
}
