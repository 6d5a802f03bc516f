/* The sweep's structures (not public): src/validate/sweep.c builds, runs, reads back
 * and merges them; the report layer's writers of sweep.json and sweep.csv
 * (src/report/sweep_results.c) read them. */
#ifndef GB_VALIDATE_SWEEP_INTERNAL_H
#define GB_VALIDATE_SWEEP_INTERNAL_H

#include "gearbench/insights.h"

#include <stddef.h>

typedef struct sweep_axis {
    char *key;
    char **values;
    size_t n;
} sweep_axis;

struct gb_sweep {
    gb_params base;
    size_t n_axes;
    sweep_axis axis[GB_SWEEP_MAX_AXES];
};

struct gb_sweep_result {
    gb_sweep *grid;
    gb_contrib_options analysis;
    size_t shard, shards;
    size_t n;
    gb_sweep_point *points;
};

/* "bearing_<body>_<dir>" into buf[n], returned: the key of a bearing force in sweep.json */
const char *gb_sweep_bearing_key(int b, int d, char *buf, size_t n);

#endif
