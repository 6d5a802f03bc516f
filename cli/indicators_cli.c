/* The indicators' JSON object (see indicators_cli.h). */
#include "indicators_cli.h"
#include "gearbench/output.h"

#include <math.h>

/* jansson refuses NaN: an indicator that is not defined is null */
static json_t *number(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

json_t *indicators_json(const gb_indicator_values *v)
{
    json_t *o = json_object();
    if (o == NULL)
        return NULL;
    const struct {
        const char *key;
        double value;
    } keys[] = {
        { "fm0", v->fm0 }, { "fm4", v->fm4 }, { "na4", v->na4 }, { "nb4", v->nb4 },
        { "m6a", v->m6a }, { "m8a", v->m8a }, { "energy_ratio", v->energy_ratio },
        { "sideband_level_factor", v->sideband_level_factor }, { "ser", v->ser },
        { "kurtosis", v->kurtosis }, { "rms", v->rms }, { "crest_factor", v->crest_factor },
        { "peak_to_peak", v->peak_to_peak }, { "rms_residual", v->rms_residual },
        { "rms_difference", v->rms_difference },
    };
    int rc = 0;
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
        rc |= gb_json_set(o, keys[i].key, number(keys[i].value));
    rc |= gb_json_set(o, "run_length", json_integer((json_int_t)v->run_length));
    rc |= gb_json_set(o, "mesh_harmonics", json_integer((json_int_t)v->mesh_harmonics));
    rc |= gb_json_set(o, "ser_sidebands", json_integer((json_int_t)v->ser_sidebands));
    rc |= gb_json_set(o, "nb4_halfwidth", json_integer((json_int_t)v->nb4_halfwidth));
    if (rc != 0) {
        json_decref(o);
        return NULL;
    }
    return o;
}
