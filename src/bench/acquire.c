/* The numerical bench's acquisition (docs/model.md, docs/design.md): the model
 * (src/model, gb_model_integrate) hands over its state at every output time; this
 * records, at the bench sample rate, the bearing forces, angles, transmission error
 * (delta), mesh force, input-shaft torque and band-limited tach pulse trains, with the
 * run's metadata, so that the same measurement chain processes model and bench. */
#include "bench/bench_internal.h"
#include "model/model_internal.h"

#include "gearbench/bench.h"
#include "gearbench/error.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum {
    CH_BWX, CH_BWY, CH_BWZ, CH_BGX, CH_BGY, CH_BGZ, CH_THW, CH_THG, CH_TE, CH_FM, CH_TQ,
    NCH
};
static const char *const ch_names[NCH] = {
    "bearing_worm_x", "bearing_worm_y", "bearing_worm_z", "bearing_gear_x", "bearing_gear_y",
    "bearing_gear_z", "theta_worm", "theta_gear", "te", "mesh_force", "torque_worm"};
static const char *const ch_units[NCH] = {"N", "N", "N", "N", "N", "N", "rad", "rad",
                                          "m", "N", "N m"};

/* Extra angle samples past the record, so that the pulse synthesis has the shaft angle
 * at and a little beyond the last output sample. */
enum { THETA_MARGIN = 64 };

static int add_meta(gb_recording *rec, const gb_model *m, long steps, long nfe, double h_rk4)
{
    const gb_params *p = &m->p;
    int rc = GB_OK;
#define NUM(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_number(rec, k, v)
#define STR(k, v) if (rc == GB_OK) rc = gb_recording_set_meta_string(rec, k, v)
    NUM("speed_rpm", p->worm_speed_rad_s * 60.0 / (2.0 * M_PI));
    NUM("torque_Nm", p->gear_torque_Nm);
    STR("integrator", gb_integrator_name(p->integrator));
    if (p->integrator == GB_INTEGRATOR_RK4) {
        NUM("step_s", h_rk4);
    } else {
        NUM("rtol", p->rtol);
        NUM("atol", p->atol);
    }
    NUM("solver_steps", (double)steps);
    NUM("rhs_evals", (double)nfe);
    NUM("mu", p->mu);
    STR("normal_force", p->normal_force == GB_NORMAL_ELASTIC ? "elastic" : "total");
    NUM("alpha_per_s", p->alpha_per_s);
    NUM("beta_s", p->beta_s);
    NUM("duration_s", p->duration_s);
    NUM("settle_s", p->settle_s);
    NUM("lead_angle_deg", m->lambda * 180.0 / M_PI);
    STR("hand", p->hand > 0 ? "right" : "left");
    STR("rotation", p->rotation > 0 ? "cw" : "ccw");
    NUM("worm_starts", p->worm_starts);
    NUM("gear_teeth", p->gear_teeth);
    NUM("worm_radius_m", p->worm_radius_m);
    NUM("gear_radius_m", p->gear_radius_m);
    NUM("pressure_angle_deg", p->pressure_angle_rad * 180.0 / M_PI);
    STR("mesh_stiffness", m->surf ? p->mesh_surface : "constant");
    if (m->surf == NULL)
        NUM("mesh_constant_N_per_m", m->k_const);
    STR("te_convention", "te = delta = v . q, mesh compression, positive when the worm leads "
                         "the gear");
    STR("bearing_convention", "force of the body on its bearing (spring + damper), +x/+y/+z");
    STR("description", "gearbench numerical bench: 8-DOF worm gear LP model");
    /* the laws (docs/model.md "Speed and torque laws"): speed_rpm / torque_Nm above are
     * their values at the simulation's start */
    if (m->speed_law != NULL) {
        STR("speed_profile", p->speed_profile);
        NUM("speed_rpm_end", gb_law_value(m->speed_law, p->duration_s));
    }
    if (m->torque_law != NULL) {
        STR("torque_profile", p->torque_profile);
        NUM("torque_Nm_end", gb_law_value(m->torque_law, p->duration_s));
    }
#undef NUM
#undef STR
    return rc;
}

/* ---- the recording a block at a time (gb_simulate_sink) ----
 * The acquisition side of a streamed run: every recorded sample's channels go into
 * block buffers; the shaft angles into the pulse streams a block at a time; a block of
 * every channel goes to the sink once the pulse trains have caught up with it (they
 * trail the angles by the filter's reach). */
enum { SINK_BLOCK = 8192 };

typedef struct sink_state {
    const gb_sim_sink *sink;
    int tach;                     /* tach channels: the shaft turns */
    size_t B, cap, n, n_theta;
    size_t base;                  /* the sample buf[.][0] holds */
    size_t ct, cw, cg;            /* held: trajectory, tach_worm, tach_gear */
    double *buf[NCH + 2];         /* [cap] */
    double *thw, *thg;            /* [B]: angles not yet pushed */
    size_t pend;
    gb_pulse_stream *sw, *sg;
} sink_state;

static void sink_free(sink_state *st)
{
    for (int c = 0; c < NCH + 2; c++)
        free(st->buf[c]);
    free(st->thw);
    free(st->thg);
    gb_pulse_stream_destroy(st->sw);
    gb_pulse_stream_destroy(st->sg);
}

static int sink_open(sink_state *st, const gb_sim_sink *sink, const gb_params *p, double fs,
                     size_t n, size_t n_theta)
{
    memset(st, 0, sizeof *st);
    st->sink = sink;
    st->tach = p->worm_speed_rad_s > 0.0;
    st->B = sink->block_samples > 0 ? sink->block_samples : SINK_BLOCK;
    st->cap = 3 * st->B + 2 * THETA_MARGIN + 64;
    st->n = n;
    st->n_theta = n_theta;
    const size_t nc = NCH + (st->tach ? 2 : 0);
    for (size_t c = 0; c < nc; c++)
        if ((st->buf[c] = malloc(st->cap * sizeof *st->buf[c])) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
    if (st->tach) {
        st->thw = malloc(st->B * sizeof *st->thw);
        st->thg = malloc(st->B * sizeof *st->thg);
        if (st->thw == NULL || st->thg == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, p->worm_ppr);
        if ((st->sw = gb_pulse_stream_create(n_theta, fs, n, &so)) == NULL) {
            gb_error_prefix("tach_worm: ");
            return gb_error_code();
        }
        gb_pulse_synth_options_init(&so, p->gear_ppr);
        if ((st->sg = gb_pulse_stream_create(n_theta, fs, n, &so)) == NULL) {
            gb_error_prefix("tach_gear: ");
            return gb_error_code();
        }
    }
    const char *names[NCH + 2], *units[NCH + 2];
    int ppr[NCH + 2] = { 0 };
    for (int c = 0; c < NCH; c++) {
        names[c] = ch_names[c];
        units[c] = ch_units[c];
    }
    names[NCH] = "tach_worm";
    names[NCH + 1] = "tach_gear";
    units[NCH] = units[NCH + 1] = "V";
    ppr[NCH] = p->worm_ppr;
    ppr[NCH + 1] = p->gear_ppr;
    const gb_sim_layout l = { .n_channels = nc, .names = names, .units = units, .ppr = ppr,
                              .sample_rate = fs, .length = n };
    gb_error_clear();
    if (sink->begin != NULL && sink->begin(&l, sink->user) != 0)
        return gb_error_code() != GB_OK ? gb_error_code() : gb_error_set(GB_ECANCELLED, "cancelled");
    return GB_OK;
}

/* hand every whole block held (and at the end the rest) to the sink */
static int sink_emit(sink_state *st, int final)
{
    const size_t nc = NCH + (st->tach ? 2 : 0);
    size_t avail = st->ct;
    if (st->tach) {
        avail = st->cw < avail ? st->cw : avail;
        avail = st->cg < avail ? st->cg : avail;
    }
    size_t off = 0;
    while (avail - off >= st->B || (final && avail > off)) {
        size_t m = avail - off < st->B ? avail - off : st->B;
        const double *x[NCH + 2];
        for (size_t c = 0; c < nc; c++)
            x[c] = st->buf[c] + off;
        gb_error_clear();
        if (st->sink->block(st->base + off, m, x, st->sink->user) != 0)   /* its own error, if it set one */
            return gb_error_code() != GB_OK ? gb_error_code() : gb_error_set(GB_ECANCELLED, "cancelled");
        off += m;
    }
    if (off > 0) {
        for (int c = 0; c < NCH; c++)
            memmove(st->buf[c], st->buf[c] + off, (st->ct - off) * sizeof *st->buf[c]);
        if (st->tach) {
            memmove(st->buf[NCH], st->buf[NCH] + off, (st->cw - off) * sizeof *st->buf[NCH]);
            memmove(st->buf[NCH + 1], st->buf[NCH + 1] + off, (st->cg - off) * sizeof *st->buf[NCH + 1]);
            st->cw -= off;
            st->cg -= off;
        }
        st->ct -= off;
        st->base += off;
    }
    return GB_OK;
}

/* recorded sample j (j < n_theta; the trajectory for j < n) */
static int sink_sample(sink_state *st, const gb_model *m, size_t j, const gb_model_state *s)
{
    if (j < st->n) {
        for (int c = 0; c < 3; c++) {
            st->buf[CH_BWX + c][st->ct] = s->bearing_worm[c];
            st->buf[CH_BGX + c][st->ct] = s->bearing_gear[c];
        }
        st->buf[CH_THW][st->ct] = s->q[3];
        st->buf[CH_THG][st->ct] = s->q[7];
        st->buf[CH_TE][st->ct] = s->delta;
        st->buf[CH_FM][st->ct] = s->mesh_force;
        st->buf[CH_TQ][st->ct] = s->input_torque;
        st->ct++;
    }
    const int last = j + 1 == (st->tach ? st->n_theta : st->n);
    if (st->tach) {
        /* the angles measured positive along each shaft's rotation, as the whole
         * synthesis scales them */
        st->thw[st->pend] = s->q[3];
        st->thw[st->pend] *= gb_bench_shaft_sign(&m->p, 0);
        st->thg[st->pend] = s->q[7];
        st->thg[st->pend] *= gb_bench_shaft_sign(&m->p, 1);
        st->pend++;
        if (st->pend == st->B || last) {
            int rc = gb_pulse_stream_push(st->sw, st->thw, st->pend);
            if (rc != GB_OK) {
                gb_error_prefix("tach_worm: ");
                return rc;
            }
            if ((rc = gb_pulse_stream_push(st->sg, st->thg, st->pend)) != GB_OK) {
                gb_error_prefix("tach_gear: ");
                return rc;
            }
            st->pend = 0;
            st->cw += gb_pulse_stream_read(st->sw, st->buf[NCH] + st->cw, st->cap - st->cw);
            st->cg += gb_pulse_stream_read(st->sg, st->buf[NCH + 1] + st->cg, st->cap - st->cg);
        }
    }
    return sink_emit(st, last);
}

/* What one run acquires: the whole recording's channels (whole), the blocks for a sink
 * (sink), the caller's observer. */
typedef struct acquisition {
    int whole;
    double *ch[NCH], *thw, *thg;   /* whole: [n], angles [n + THETA_MARGIN] */
    const gb_sim_sink *to_sink;    /* or NULL */
    sink_state *sink;              /* open (NULL until the run starts, or without a sink) */
    gb_sim_observer fn;
    void *fn_user;
    sink_state state;
} acquisition;

static int acquisition_alloc(acquisition *a, size_t n, size_t n_theta)
{
    for (int c = 0; c < NCH; c++)
        if ((a->ch[c] = malloc(n * sizeof *a->ch[c])) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory for %zu samples", n);
    a->thw = malloc(n_theta * sizeof *a->thw);
    a->thg = malloc(n_theta * sizeof *a->thg);
    if (a->thw == NULL || a->thg == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory for %zu samples", n_theta);
    return GB_OK;
}

static void acquisition_free(acquisition *a)
{
    for (int c = 0; c < NCH; c++)
        free(a->ch[c]);
    free(a->thw);
    free(a->thg);
}

/* gb_model_start_fn: the sink's begin once the model can run, and the whole channels */
static int acquire_start(const gb_model_run *run, void *user)
{
    acquisition *a = user;
    const gb_params *p = &run->model->p;
    const size_t n_theta = run->n + THETA_MARGIN;
    if (a->whole) {
        int rc = acquisition_alloc(a, run->n, n_theta);
        if (rc != GB_OK)
            return rc;
    }
    if (a->to_sink != NULL) {
        int rc = sink_open(&a->state, a->to_sink, p, run->fs, run->n, n_theta);
        if (rc != GB_OK)
            return rc;
        a->sink = &a->state;
    }
    return GB_OK;
}

/* gb_model_sample_fn: output sample j of the run */
static int acquire_sample(const gb_model_run *run, size_t j, const gb_model_state *s, void *user)
{
    acquisition *a = user;
    if (a->whole) {
        a->thw[j] = s->q[3];
        a->thg[j] = s->q[7];
    }
    int rc;
    if (a->sink != NULL && (a->sink->tach || j < run->n) &&
        (rc = sink_sample(a->sink, run->model, j, s)) != GB_OK)
        return rc;
    if (j >= run->n)
        return GB_OK;
    if (a->whole) {
        for (int c = 0; c < 3; c++) {
            a->ch[CH_BWX + c][j] = s->bearing_worm[c];
            a->ch[CH_BGX + c][j] = s->bearing_gear[c];
        }
        a->ch[CH_THW][j] = s->q[3];
        a->ch[CH_THG][j] = s->q[7];
        a->ch[CH_TE][j] = s->delta;
        a->ch[CH_FM][j] = s->mesh_force;
        a->ch[CH_TQ][j] = s->input_torque;
    }
    if (a->fn != NULL && a->fn(s, a->fn_user) != 0)
        return gb_error_set(GB_ECANCELLED, "cancelled by the observer at t = %g s", s->t);
    return GB_OK;
}

/* The pulse trains from the whole angles (a shaft at rest gives no pulses and no
 * channel), added with their ppr. */
static int add_tachs(gb_recording *rec, const gb_params *p, acquisition *a, size_t n_theta, double fs,
                     size_t n)
{
    if (!(p->worm_speed_rad_s > 0.0))
        return GB_OK;
    for (int shaft = 0; shaft < 2; shaft++) {
        const char *name = shaft ? "tach_gear" : "tach_worm";
        const int ppr = shaft ? p->gear_ppr : p->worm_ppr;
        double *x = malloc(n * sizeof *x);
        if (x == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, ppr);
        int rc = gb_bench_tach(p, shaft, shaft ? a->thg : a->thw, n_theta, fs, &so, x, n);
        if (rc != GB_OK) {
            free(x);
            return gb_error_prefix("%s: ", name);
        }
        rc = gb_recording_add_owned(rec, name, "V", fs, x, n);
        if (rc == GB_OK)
            rc = gb_recording_set_ppr(rec, (size_t)gb_recording_find(rec, name), ppr);
        if (rc != GB_OK)
            return rc;
    }
    return GB_OK;
}

/* The whole recording: the trajectory's channels (handed over), the tachs, /meta. */
static int build_recording(const gb_model *m, const gb_model_run *run, acquisition *a,
                           gb_recording **out)
{
    gb_recording *rec = gb_recording_create();
    if (rec == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = GB_OK;
    for (int c = 0; c < NCH && rc == GB_OK; c++) {
        rc = gb_recording_add_owned(rec, ch_names[c], ch_units[c], run->fs, a->ch[c], run->n);
        a->ch[c] = NULL;
    }
    if (rc == GB_OK)
        rc = add_tachs(rec, &m->p, a, run->n + THETA_MARGIN, run->fs, run->n);
    if (rc == GB_OK)
        rc = add_meta(rec, m, run->steps, run->rhs_evals, run->h_rk4);
    if (rc != GB_OK) {
        gb_recording_destroy(rec);
        return rc;
    }
    *out = rec;
    return GB_OK;
}

/* gb_simulate_observe's run, recording whole (out), a block at a time (sink) or not
 * at all; *meta_out (sink) the metadata alone. */
static int simulate_run(const gb_params *p, gb_sim_observer fn, void *fn_user, gb_recording **out,
                        const gb_sim_sink *sink, gb_recording **meta_out, gb_progress_fn progress,
                        void *user)
{
    if (out != NULL)
        *out = NULL;
    if (meta_out != NULL)
        *meta_out = NULL;
    gb_model *m = gb_model_create(p);
    if (m == NULL)
        return gb_error_code();
    acquisition a = { .whole = out != NULL, .to_sink = sink, .fn = fn, .fn_user = fn_user };
    /* the angles past the record only for pulse trains */
    const size_t extra = a.whole || (sink != NULL && m->p.worm_speed_rad_s > 0.0) ? THETA_MARGIN : 0;
    gb_model_run run;
    int rc = gb_model_integrate(m, extra, acquire_start, acquire_sample, &a, progress, user, &run);
    if (rc != GB_OK)
        goto done;
    if (sink != NULL && meta_out != NULL) {
        if ((*meta_out = gb_recording_create()) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        if ((rc = add_meta(*meta_out, m, run.steps, run.rhs_evals, run.h_rk4)) != GB_OK) {
            gb_recording_destroy(*meta_out);
            *meta_out = NULL;
            goto done;
        }
    }
    if (a.whole)
        rc = build_recording(m, &run, &a, out);
done:
    sink_free(&a.state);
    acquisition_free(&a);
    gb_model_destroy(m);
    return rc;
}

int gb_simulate_observe(const gb_params *p, gb_sim_observer fn, void *fn_user,
                        gb_recording **out, gb_progress_fn progress, void *user)
{
    return simulate_run(p, fn, fn_user, out, NULL, NULL, progress, user);
}

int gb_simulate_sink(const gb_params *p, const gb_sim_sink *sink, gb_recording **meta,
                     gb_progress_fn progress, void *user)
{
    if (meta != NULL)
        *meta = NULL;
    if (sink == NULL || sink->block == NULL)
        return gb_error_set(GB_EINVAL, "gb_simulate_sink: no sink");
    return simulate_run(p, NULL, NULL, NULL, sink, meta, progress, user);
}

int gb_simulate(const gb_params *p, gb_recording **out, gb_progress_fn progress, void *user)
{
    if (out == NULL)
        return gb_error_set(GB_EINVAL, "gb_simulate: no output");
    return gb_simulate_observe(p, NULL, NULL, out, progress, user);
}
