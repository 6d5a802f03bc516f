/* The numerical bench (docs/model.md): simulate the LP model from its mean operating
 * point, discard the settling, and record at the bench sample rate the bearing forces,
 * angles, transmission error (delta), mesh force, input-shaft torque and band-limited
 * tach pulse trains, so that the same measurement chain processes model and bench. */
#include "model/model_internal.h"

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
        st->thw[st->pend] *= m->cr;
        st->thg[st->pend] = s->q[7];
        st->thg[st->pend] *= -m->ch * m->cr;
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
    int rc = GB_OK;
    gb_stepper *st = NULL;
    gb_recording *rec = NULL;
    double *ch[NCH] = {0}, *thw = NULL, *thg = NULL, *pw = NULL, *pg = NULL;
    sink_state ss;
    memset(&ss, 0, sizeof ss);

    double fs = p->sample_rate_Hz, dt = 1.0 / fs;
    size_t n_settle = (size_t)llround(p->settle_s * fs);
    size_t n = (size_t)llround(p->duration_s * fs);
    size_t n_theta = n + THETA_MARGIN;

    gb_stepper_options opt;
    gb_stepper_options_from_params(&opt, p);
    double h_rk4 = 0.0;
    if (opt.integrator == GB_INTEGRATOR_RK4) {
        /* The largest step not above the request that divides the output interval. */
        double sub = ceil(dt / opt.step_s * (1.0 - 1e-12));
        h_rk4 = dt / (sub < 1.0 ? 1.0 : sub);
        opt.step_s = h_rk4;
    }
    double u0[GB_NDOF], delta0, k0;
    if ((rc = gb_model_statics_core(m, u0, &delta0, &k0)) != GB_OK)
        goto done;
    st = gb_stepper_create(m, &opt);
    if (st == NULL) {
        rc = gb_error_code();
        goto done;
    }
    double y[GB_NSTATE] = {0};
    memcpy(y, u0, sizeof u0);
    if ((rc = gb_stepper_reset(st, 0.0, y)) != GB_OK)
        goto done;

    if (out != NULL) {
        for (int c = 0; c < NCH; c++) {
            ch[c] = malloc(n * sizeof *ch[c]);
            if (ch[c] == NULL) {
                rc = gb_error_set(GB_ENOMEM, "out of memory for %zu samples", n);
                goto done;
            }
        }
        thw = malloc(n_theta * sizeof *thw);
        thg = malloc(n_theta * sizeof *thg);
        if (thw == NULL || thg == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory for %zu samples", n_theta);
            goto done;
        }
    }

    if (sink != NULL && (rc = sink_open(&ss, sink, p, fs, n, n_theta)) != GB_OK)
        goto done;

    /* Settling: integrate straight through (cvode picks its steps, rk4 uses h_rk4). */
    double t_total = (double)(n_settle + n) * dt;
    if (n_settle > 0 && (rc = gb_stepper_advance(st, (double)n_settle * dt, y)) != GB_OK)
        goto done;
    if (progress != NULL && progress(t_total > 0 ? (double)n_settle * dt / t_total : 0, user)) {
        rc = gb_error_set(GB_ECANCELLED, "cancelled");
        goto done;
    }
    size_t every = n / 200 + 1;
    gb_model_state s;
    for (size_t j = 0; j < n_theta; j++) {
        double t = (double)(n_settle + j) * dt;
        if ((rc = gb_stepper_advance(st, t, y)) != GB_OK)
            goto done;
        gb_model_evaluate(m, t, y, &s);
        if (out != NULL) {
            thw[j] = s.q[3];
            thg[j] = s.q[7];
        }
        if (sink != NULL && (ss.tach || j < n) && (rc = sink_sample(&ss, m, j, &s)) != GB_OK)
            goto done;
        if (j >= n)
            continue;
        if (out != NULL) {
            for (int c = 0; c < 3; c++) {
                ch[CH_BWX + c][j] = s.bearing_worm[c];
                ch[CH_BGX + c][j] = s.bearing_gear[c];
            }
            ch[CH_THW][j] = s.q[3];
            ch[CH_THG][j] = s.q[7];
            ch[CH_TE][j] = s.delta;
            ch[CH_FM][j] = s.mesh_force;
            ch[CH_TQ][j] = s.input_torque;
        }
        if (fn != NULL && fn(&s, fn_user) != 0) {
            rc = gb_error_set(GB_ECANCELLED, "cancelled by the observer at t = %g s", t);
            goto done;
        }
        if (progress != NULL && (j % every == every - 1 || j + 1 == n) &&
            progress((double)(n_settle + j + 1) * dt / t_total, user)) {
            rc = gb_error_set(GB_ECANCELLED, "cancelled");
            goto done;
        }
        /* Without a recording (or pulse trains) the margin samples are not needed. */
        if (out == NULL && (sink == NULL || !ss.tach) && j + 1 == n)
            break;
    }
    if (sink != NULL && meta_out != NULL) {
        long steps = 0, nfe = 0;
        gb_stepper_stats(st, &steps, &nfe);
        if ((*meta_out = gb_recording_create()) == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        if ((rc = add_meta(*meta_out, m, steps, nfe, h_rk4)) != GB_OK) {
            gb_recording_destroy(*meta_out);
            *meta_out = NULL;
            goto done;
        }
    }
    if (out == NULL)
        goto done;

    rec = gb_recording_create();
    if (rec == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    for (int c = 0; c < NCH; c++) {
        rc = gb_recording_add_owned(rec, ch_names[c], ch_units[c], fs, ch[c], n);
        ch[c] = NULL;
        if (rc != GB_OK)
            goto done;
    }
    /* Tach pulse trains from the angles measured positive along each shaft's rotation
     * (C_R theta_w, -C_H C_R theta_g); a shaft at rest gives no pulses and no channel. */
    if (p->worm_speed_rad_s > 0.0) {
        for (size_t j = 0; j < n_theta; j++) {
            thw[j] *= m->cr;
            thg[j] *= -m->ch * m->cr;
        }
        pw = malloc(n * sizeof *pw);
        pg = malloc(n * sizeof *pg);
        if (pw == NULL || pg == NULL) {
            rc = gb_error_set(GB_ENOMEM, "out of memory");
            goto done;
        }
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, p->worm_ppr);
        if ((rc = gb_pulse_synthesize(thw, n_theta, fs, pw, n, fs, &so, NULL, NULL)) != GB_OK) {
            gb_error_prefix("tach_worm: ");
            goto done;
        }
        gb_pulse_synth_options_init(&so, p->gear_ppr);
        if ((rc = gb_pulse_synthesize(thg, n_theta, fs, pg, n, fs, &so, NULL, NULL)) != GB_OK) {
            gb_error_prefix("tach_gear: ");
            goto done;
        }
        rc = gb_recording_add_owned(rec, "tach_worm", "V", fs, pw, n);
        pw = NULL;
        if (rc == GB_OK)
            rc = gb_recording_set_ppr(rec, (size_t)gb_recording_find(rec, "tach_worm"),
                                      p->worm_ppr);
        if (rc != GB_OK)
            goto done;
        rc = gb_recording_add_owned(rec, "tach_gear", "V", fs, pg, n);
        pg = NULL;
        if (rc == GB_OK)
            rc = gb_recording_set_ppr(rec, (size_t)gb_recording_find(rec, "tach_gear"),
                                      p->gear_ppr);
        if (rc != GB_OK)
            goto done;
    }
    long steps = 0, nfe = 0;
    gb_stepper_stats(st, &steps, &nfe);
    if ((rc = add_meta(rec, m, steps, nfe, h_rk4)) != GB_OK)
        goto done;
    *out = rec;
    rec = NULL;
done:
    sink_free(&ss);
    for (int c = 0; c < NCH; c++)
        free(ch[c]);
    free(thw);
    free(thg);
    free(pw);
    free(pg);
    gb_recording_destroy(rec);
    gb_stepper_destroy(st);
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
