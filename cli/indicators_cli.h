/* cli/indicators_cli.h — the gear condition indicators of the chain's TSAs, as `tsa
 * --json` and `gearbench indicators` print them (docs/indicators.md): one JSON object
 * per channel with the fixed keys fm0, fm4, na4, nb4, m6a, m8a, energy_ratio,
 * sideband_level_factor, ser, kurtosis, rms (null where not defined). */
#ifndef GEARBENCH_INDICATORS_CLI_H
#define GEARBENCH_INDICATORS_CLI_H

#include <jansson.h>

#include "gearbench/indicators.h"

/* The object of one TSA's values (NULL when out of memory). */
json_t *indicators_json(const gb_indicator_values *v);

#endif
