/* The force contributions of the LP model's equation of motion (paper section 5.3,
 * Table 8: meshing K q, viscous alpha M qdot + beta K qdot, friction K_f q = mu N t of
 * docs/model.md), recorded beside the numerical bench's channels and taken through the same
 * measurement chain (tach_worm -> TSA over worm revolutions -> orders) as every other
 * signal, so that their means (Fig. 26) and mesh harmonics (Fig. 27) compare with the
 * validation's Index_TSA. Also the mean powers and the efficiency of the point. */
#include "gearbench/insights.h"
#include "gearbench/bench.h"

#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const body_names[GB_CONTRIB_BODIES] = {"worm", "gear"};
static const char *const dir_names[GB_CONTRIB_DIRS] = {"x", "y", "z"};
static const char *const kind_names[GB_CONTRIB_KINDS] = {"mesh", "viscous", "friction"};

const char *gb_contrib_body_name(int body)
{
    return body >= 0 && body < GB_CONTRIB_BODIES ? body_names[body] : NULL;
}

const char *gb_contrib_dir_name(int dir)
{
    return dir >= 0 && dir < GB_CONTRIB_DIRS ? dir_names[dir] : NULL;
}

const char *gb_contrib_kind_name(int kind)
{
    return kind >= 0 && kind < GB_CONTRIB_KINDS ? kind_names[kind] : NULL;
}

int gb_contrib_channel_name(int body, int dir, int kind, char *buf, size_t n)
{
    if (gb_contrib_body_name(body) == NULL || gb_contrib_dir_name(dir) == NULL ||
        gb_contrib_kind_name(kind) == NULL || buf == NULL)
        return gb_error_set(GB_EINVAL, "no contribution (body %d, direction %d, kind %d)", body,
                            dir, kind);
    int len = snprintf(buf, n, "%s_%s_%s", kind_names[kind], body_names[body], dir_names[dir]);
    if (len < 0 || (size_t)len >= n)
        return gb_error_set(GB_EINVAL, "buffer of %zu bytes too small for a channel name", n);
    return GB_OK;
}

int gb_contrib_bearing_name(int body, int dir, char *buf, size_t n)
{
    if (gb_contrib_body_name(body) == NULL || gb_contrib_dir_name(dir) == NULL || buf == NULL)
        return gb_error_set(GB_EINVAL, "no bearing (body %d, direction %d)", body, dir);
    int len = snprintf(buf, n, "bearing_%s_%s", body_names[body], dir_names[dir]);
    if (len < 0 || (size_t)len >= n)
        return gb_error_set(GB_EINVAL, "buffer of %zu bytes too small for a channel name", n);
    return GB_OK;
}

void gb_contrib_options_init(gb_contrib_options *opt)
{
    if (opt == NULL)
        return;
    opt->samples_per_rev = 1024;
    opt->mesh_order = 0;
}

/* The series the observer collects: 18 contributions, then the two powers. */
enum { N_CONTRIB = GB_CONTRIB_BODIES * GB_CONTRIB_DIRS * GB_CONTRIB_KINDS };
enum { SER_POWER_IN = N_CONTRIB, SER_POWER_OUT, N_SERIES };

static size_t series_slot(int body, int dir, int kind)
{
    return ((size_t)body * GB_CONTRIB_DIRS + (size_t)dir) * GB_CONTRIB_KINDS + (size_t)kind;
}

typedef struct collector {
    double *x[N_SERIES];
    size_t n, j;
    double motor_speed;   /* rad/s, magnitude: the motor turns at exactly this speed */
} collector;

static int observe(const gb_model_state *s, void *user)
{
    collector *c = user;
    if (c->j >= c->n)
        return 1; /* more samples than the duration gives: a contract was broken */
    for (int b = 0; b < GB_CONTRIB_BODIES; b++) {
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            int dof = 4 * b + d;
            c->x[series_slot(b, d, GB_CONTRIB_MESH)][c->j] = s->mesh[dof];
            c->x[series_slot(b, d, GB_CONTRIB_VISCOUS)][c->j] = s->viscous[dof];
            c->x[series_slot(b, d, GB_CONTRIB_FRICTION)][c->j] = s->friction[dof];
        }
    }
    /* The motor is the nominal rigid motion, so the input power is the shaft torque
     * times the set speed; the load takes -external . qdot from the gear. */
    c->x[SER_POWER_IN][c->j] = s->input_torque * c->motor_speed;
    c->x[SER_POWER_OUT][c->j] = -s->external[7] * s->qdot[7];
    c->j++;
    return 0;
}

int gb_contributions_simulate(const gb_params *p, gb_recording **series,
                              gb_progress_fn progress, void *user)
{
    if (series == NULL)
        return gb_error_set(GB_EINVAL, "contributions: no output");
    *series = NULL;
    if (p == NULL)
        return gb_error_set(GB_EINVAL, "contributions: no parameters");
    if (gb_params_validate(p) != GB_OK)
        return gb_error_code();
    if (!(p->worm_speed_rad_s > 0.0))
        return gb_error_set(GB_EDATA, "contributions: the worm does not turn (speed 0): no "
                                      "revolutions to average over");
    double n_real = p->duration_s * p->sample_rate_Hz;
    if (!(n_real >= 1.0 && n_real < 1e10))
        return gb_error_set(GB_ECONFIG, "simulation.duration_s: %g s at %g Hz is not a usable "
                            "record length", p->duration_s, p->sample_rate_Hz);
    collector c = {.n = (size_t)llround(n_real), .motor_speed = p->worm_speed_rad_s};
    int rc = GB_OK;
    gb_recording *rec = NULL;
    for (int k = 0; k < N_SERIES; k++) {
        if ((c.x[k] = malloc(c.n * sizeof *c.x[k])) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory for %zu samples", c.n);
            goto done;
        }
    }
    if ((rc = gb_simulate_observe(p, observe, &c, &rec, progress, user)) != GB_OK)
        goto done;
    if (c.j != c.n) {
        rc = gb_error_set(GB_EINVAL, "contributions: the simulation recorded %zu samples, "
                          "expected %zu", c.j, c.n);
        goto done;
    }
    for (int b = 0; b < GB_CONTRIB_BODIES; b++) {
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                char name[48];
                gb_contrib_channel_name(b, d, k, name, sizeof name);
                size_t slot = series_slot(b, d, k);
                rc = gb_recording_add_owned(rec, name, "N", p->sample_rate_Hz, c.x[slot], c.n);
                c.x[slot] = NULL;
                if (rc != GB_OK)
                    goto done;
            }
        }
    }
    rc = gb_recording_add_owned(rec, "power_in", "W", p->sample_rate_Hz, c.x[SER_POWER_IN], c.n);
    c.x[SER_POWER_IN] = NULL;
    if (rc == GB_OK)
        rc = gb_recording_add_owned(rec, "power_out", "W", p->sample_rate_Hz,
                                    c.x[SER_POWER_OUT], c.n);
    c.x[SER_POWER_OUT] = NULL;
    if (rc != GB_OK)
        goto done;
    *series = rec;
    rec = NULL;
done:
    for (int k = 0; k < N_SERIES; k++)
        free(c.x[k]);
    gb_recording_destroy(rec);
    return rc;
}

/* Channels the analysis takes through the chain, in this order: contributions (by
 * series_slot), bearing forces (body, direction), te, power_in, power_out. */
enum { CH_BEARING = N_CONTRIB, CH_TE = CH_BEARING + 6, CH_PIN, CH_POUT, N_CHAIN };

int gb_contributions_analyse(const gb_recording *series, const gb_contrib_options *opt,
                             gb_contributions *out)
{
    if (series == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "contributions: NULL argument");
    gb_contrib_options o;
    gb_contrib_options_init(&o);
    if (opt != NULL)
        o = *opt;
    size_t order = o.mesh_order;
    if (order == 0) {
        double zw = 0.0;
        if (gb_recording_get_meta_number(series, "worm_starts", &zw) != GB_OK || !(zw >= 1.0) ||
            zw > 1e6 || zw != floor(zw))
            return gb_error_set(GB_EINVAL, "contributions: the recording has no usable meta "
                                           "'worm_starts': give the mesh order");
        order = (size_t)zw;
    }
    size_t S = o.samples_per_rev;
    if (S < 4 || S % 2 != 0 || S > (1u << 24) || order > S / 6 ||
        GB_CONTRIB_HARMONICS * order >= S / 2)
        return gb_error_set(GB_EINVAL, "contributions: %zu samples per revolution (even, in "
                            "[4, 2^24]) cannot hold %d harmonics of order %zu", S,
                            GB_CONTRIB_HARMONICS, order);

    char names[N_CHAIN][48];
    const char *list[N_CHAIN];
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            for (int k = 0; k < GB_CONTRIB_KINDS; k++)
                gb_contrib_channel_name(b, d, k, names[series_slot(b, d, k)], sizeof names[0]);
            gb_contrib_bearing_name(b, d, names[CH_BEARING + 3 * b + d], sizeof names[0]);
        }
    snprintf(names[CH_TE], sizeof names[0], "te");
    snprintf(names[CH_PIN], sizeof names[0], "power_in");
    snprintf(names[CH_POUT], sizeof names[0], "power_out");
    for (int i = 0; i < N_CHAIN; i++)
        list[i] = names[i];

    gb_chain_options co;
    gb_chain_options_init(&co);
    co.tach = "tach_worm";
    co.samples_per_rev = S;
    co.mesh_order = order;
    co.channels = list;
    co.n_channels = N_CHAIN;
    gb_chain_result *res = gb_chain_run(series, &co);
    if (res == NULL)
        return gb_error_prefix("contributions: ");

    memset(out, 0, sizeof *out);
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                const gb_chain_channel *cc = &res->channels[series_slot(b, d, k)];
                gb_contrib_value *v = &out->value[b][d][k];
                v->mean = cc->orders[0];
                v->harmonics = 0.0;
                for (int h = 0; h < GB_CONTRIB_HARMONICS; h++) {
                    v->harmonic[h] = cc->orders[(size_t)(h + 1) * order];
                    v->harmonics += v->harmonic[h];
                }
            }
            const gb_chain_channel *bc = &res->channels[CH_BEARING + 3 * b + d];
            out->bearing_mean[b][d] = bc->orders[0];
            out->bearing_index[b][d] = bc->index;
        }
    out->te_index = res->channels[CH_TE].index;
    out->power_in_W = res->channels[CH_PIN].orders[0];
    out->power_out_W = res->channels[CH_POUT].orders[0];
    out->efficiency = out->power_in_W > 0.0 ? out->power_out_W / out->power_in_W : NAN;
    out->mean_rpm = res->mean_rpm;
    out->revolutions = res->revolutions;
    out->samples_per_rev = S;
    out->mesh_order = order;
    gb_chain_result_destroy(res);
    return GB_OK;
}

int gb_contributions_compute(const gb_params *p, const gb_contrib_options *opt,
                             gb_contributions *out, gb_recording **series,
                             gb_progress_fn progress, void *user)
{
    if (series != NULL)
        *series = NULL;
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "contributions: NULL argument");
    gb_recording *rec = NULL;
    int rc = gb_contributions_simulate(p, &rec, progress, user);
    if (rc == GB_OK)
        rc = gb_contributions_analyse(rec, opt, out);
    if (rc == GB_OK && series != NULL) {
        *series = rec;
        rec = NULL;
    }
    gb_recording_destroy(rec);
    return rc;
}
