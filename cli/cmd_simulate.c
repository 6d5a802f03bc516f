/* `gearbench simulate`: the numerical bench (docs/model.md) — run the 8-DOF worm
 * gear LP model at an operating point and write a recording (HDF5 or CSV) with the
 * channels the measurement chain processes, like a bench recording. */
#include "cli.h"
#include "model_options.h"

#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char description[] =
    "Simulate the 8-DOF worm gear lumped-parameter model (paper section 2, docs/model.md) from\n"
    "its static operating point, discard simulation.settle_s, and write a recording at\n"
    "simulation.sample_rate_Hz (25600 Hz) with the channels\n"
    "  bearing_worm_x|y|z, bearing_gear_x|y|z  force of each body on its bearing, N\n"
    "  theta_worm, theta_gear                  total shaft angles (q frame), rad\n"
    "  te                                      mesh compression delta = v.q, m\n"
    "                                          (positive when the worm leads the gear)\n"
    "  mesh_force                              normal mesh force (elastic + viscous), N\n"
    "  torque_worm                             input-shaft torque, positive driving, N m\n"
    "  tach_worm, tach_gear                    band-limited tape pulse trains, V, with\n"
    "                                          ppr = simulation.worm_ppr / gear_ppr\n"
    "and /meta (speed_rpm, torque_Nm, integrator, solver_steps, ...). The recording goes\n"
    "through the same chain as a bench recording (gearbench ias / tsa / te).\n";

static const char epilog[] =
    "output: -o FILE (required) writes the recording: .csv as CSV, anything else as HDF5.\n"
    "A one-line summary goes to stderr. Example:\n"
    "  $ gearbench simulate --speed-rpm 1800 --torque-nm 12 -o sim.h5\n"
    "  gearbench simulate: 1 s at 1800 rpm, 12 N m (cvode, 13645 steps, 0.22 s): 25600\n"
    "  samples x 13 channels -> sim.h5; mean mesh force 285.2 N, input torque 0.6292 N m,\n"
    "  efficiency 0.6358\n"
    "  $ gearbench tsa sim.h5 --tach tach_worm --ppr 25 --channels bearing_gear_y --json\n"
    "  $ gearbench simulate --set damping.beta_s=1e-5 --integrator rk4 -o sim.csv\n"
    "  $ gearbench simulate --speed-profile ramp:600:3000:10 --duration 10 -o runup.h5\n"
    "\n"
    "exit codes: 0 ok, 64 bad option (a malformed ramp), 65 solver failure or a malformed\n"
    "law file, 66 parameter, surface or law file missing, 73 cannot create the output,\n"
    "74 I/O error, 78 bad parameters (a law's value out of range) or unstable rk4 step\n";

typedef struct simulate_args {
    cli_model_options mo;
    int integrator;      /* index in integrators[], -1: the file's */
    double step;
    cli_laws laws;
    cli_output out;
    int float32, quiet;
} simulate_args;

static const char *const integrators[] = {"cvode", "radau5", "rk4", NULL};

static const cli_option options[] = {
    CLI_CHOICE("integrator", simulate_args, integrator, integrators, "NAME",
               "radau5 (Radau IIA order 5, L-stable, steps on the surface's pitch cells; the "
               "shipped parameters' choice), cvode (SUNDIALS BDF, stable for any damping) or rk4 (the paper's fixed step; refused with "
               "exit 78 when the step is unstable, naming the mode and the largest stable step)"),
    CLI_DOUBLE("step", 0, simulate_args, step, 1e-12, 1.0, 0, "S",
               "rk4 step, s (simulation.step_s); rounded down to divide the output interval"),
    CLI_GROUP(simulate_args, out, cli_output_table, "", CLI_OUTPUT_FILE),
    CLI_FLAG("float32", 0, simulate_args, float32,
             "HDF5 float32 storage (halves the size; the bearing-force ripple of 1e-3 N on 200 N "
             "then keeps ~3 digits)"),
    CLI_FLAG("quiet", 0, simulate_args, quiet, "no summary line on stderr"),
    CLI_GROUP(simulate_args, mo, cli_model_table, "", 0),
    CLI_GROUP(simulate_args, laws, cli_law_table, "", 0),
    CLI_END_OPTIONS
};

extern const gb_command gb_cmd_simulate;

static double channel_mean(const gb_recording *rec, const char *name)
{
    gb_channel c;
    if (gb_recording_get(rec, name, &c) != GB_OK || c.length == 0)
        return NAN;
    double s = 0.0;
    for (size_t i = 0; i < c.length; i++)
        s += c.data[i];
    return s / (double)c.length;
}

/* -o to HDF5, CSV or WAV: the recording written block by block as it is integrated (nothing held
 * whole); the two means the summary prints summed as they pass, in sample order. */
typedef struct to_file {
    gb_recording_writer *w;
    size_t n_channels, length;
    int i_fm, i_tq;
    double s_fm, s_tq;
} to_file;

static int file_begin(const gb_sim_layout *l, void *user)
{
    to_file *f = user;
    f->n_channels = l->n_channels;
    f->length = l->length;
    f->i_fm = f->i_tq = -1;
    for (size_t i = 0; i < l->n_channels; i++) {
        if (gb_recording_writer_add(f->w, l->names[i], l->units[i], l->sample_rate, l->ppr[i],
                                    l->length) != GB_OK)
            return 1;
        if (strcmp(l->names[i], "mesh_force") == 0)
            f->i_fm = (int)i;
        if (strcmp(l->names[i], "torque_worm") == 0)
            f->i_tq = (int)i;
    }
    return 0;
}

static int file_block(size_t first, size_t n, const double *const *x, void *user)
{
    (void)first;
    to_file *f = user;
    for (size_t i = 0; i < f->n_channels; i++)
        if (gb_recording_writer_append(f->w, i, x[i], n) != GB_OK)
            return 1;
    for (size_t k = 0; f->i_fm >= 0 && k < n; k++)
        f->s_fm += x[f->i_fm][k];
    for (size_t k = 0; f->i_tq >= 0 && k < n; k++)
        f->s_tq += x[f->i_tq][k];
    return 0;
}

static int run(int argc, char **argv)
{
    const char *cmd = "simulate";
    simulate_args a = { .integrator = -1, .step = NAN };
    cli_model_options_init(&a.mo);
    int rc = cli_parse(&gb_cmd_simulate, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        return rc < 0 ? 0 : rc;
    }
    cli_model_options mo = a.mo;
    const char *output = a.out.path;
    gb_integrator_kind integrator = GB_INTEGRATOR_RADAU5; /* replaced when given */
    int have_integrator = a.integrator >= 0;
    if (have_integrator && gb_integrator_parse(integrators[a.integrator], &integrator) != GB_OK) {
        cli_model_options_free(&mo);
        return cli_fail(cmd, gb_error_code(), NULL);
    }
    double step = a.step;
    int float32 = a.float32, quiet = a.quiet;
    if (output == NULL) {
        cli_model_options_free(&mo);
        return cli_usage(cmd, "no output: give -o OUT.h5 or -o OUT.csv");
    }
    gb_params p;
    rc = cli_model_params(cmd, &mo, &p);
    cli_model_options_free(&mo);
    if (rc != 0)
        return rc;
    if ((rc = cli_laws_apply(cmd, &a.laws, &a.mo, &p)) != 0)
        return rc;
    if (have_integrator)
        p.integrator = integrator;
    if (!isnan(step))
        p.step_s = step;

    /* Refuse an uncreatable output before spending the simulation on it. */
    gb_atomic_file *probe = gb_atomic_open(output);
    if (probe == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    gb_atomic_abort(probe);

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    gb_recording *rec = NULL;
    gb_write_options wo = {.format = cli_output_format(output), .float32 = float32,
                           .deflate_level = -1};
    size_t n = 0, n_channels = 0;
    double fm = NAN, tq = NAN;
    if (cli_output_streams(output, wo.format)) {
        /* written as it is integrated (HDF5, CSV, WAV); rec holds the metadata only */
        to_file f = { .w = gb_recording_writer_create(output, &wo) };
        if (f.w == NULL)
            return cli_fail(cmd, gb_error_code(), NULL);
        gb_sim_sink sink = { .begin = file_begin, .block = file_block, .user = &f };
        rc = gb_simulate_sink(&p, &sink, &rec, cli_progress, (void *)"simulate");
        clock_gettime(CLOCK_MONOTONIC, &t1);
        /* a writer's failure inside the sink is the error, not the "cancelled" */
        if (rc == GB_OK)
            rc = gb_recording_writer_finish(f.w, rec);
        else
            gb_recording_writer_abort(f.w);
        if (rc != GB_OK) {
            gb_recording_destroy(rec);
            return cli_fail(cmd, rc, NULL);
        }
        n = f.length;
        n_channels = f.n_channels;
        if (f.i_fm >= 0 && n > 0)
            fm = f.s_fm / (double)n;
        if (f.i_tq >= 0 && n > 0)
            tq = f.s_tq / (double)n;
    } else {
        /* the other writers take a whole recording */
        rc = gb_simulate(&p, &rec, cli_progress, (void *)"simulate");
        clock_gettime(CLOCK_MONOTONIC, &t1);
        if (rc != GB_OK)
            return cli_fail(cmd, rc, NULL);
        rc = gb_recording_write(rec, output, &wo);
        if (rc != GB_OK) {
            gb_recording_destroy(rec);
            return cli_fail(cmd, rc, NULL);
        }
        gb_channel ch;
        n = gb_recording_channel(rec, 0, &ch) == GB_OK ? ch.length : 0;
        n_channels = gb_recording_count(rec);
        fm = channel_mean(rec, "mesh_force");
        tq = channel_mean(rec, "torque_worm");
    }
    if (!quiet) {
        double steps = 0, secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
        gb_recording_get_meta_number(rec, "solver_steps", &steps);
        double eta = p.gear_torque_Nm * p.worm_starts / (p.gear_teeth * tq);
        double rpm0 = p.worm_speed_rad_s * 60.0 / (2.0 * M_PI), rpm1 = NAN, T0 = p.gear_torque_Nm, T1 = NAN;
        gb_recording_get_meta_number(rec, "speed_rpm", &rpm0);
        gb_recording_get_meta_number(rec, "speed_rpm_end", &rpm1);
        gb_recording_get_meta_number(rec, "torque_Nm", &T0);
        gb_recording_get_meta_number(rec, "torque_Nm_end", &T1);
        char sp[64], tqs[64];
        if (isnan(rpm1))
            snprintf(sp, sizeof sp, "%g rpm", rpm0);
        else
            snprintf(sp, sizeof sp, "%g -> %g rpm", rpm0, rpm1);
        if (isnan(T1))
            snprintf(tqs, sizeof tqs, "%g N m", T0);
        else
            snprintf(tqs, sizeof tqs, "%g -> %g N m", T0, T1);
        fprintf(stderr,
                "gearbench %s: %g s at %s, %s (%s, %.0f steps, %.2f s): %zu samples x "
                "%zu channels -> %s; mean mesh force %.4g N, input torque %.4g N m",
                cmd, p.duration_s, sp, tqs,
                gb_integrator_name(p.integrator), steps, secs, n,
                n_channels, output, fm, tq);
        /* the efficiency from the means holds at one operating point only */
        if (tq > 0.0 && p.gear_torque_Nm > 0.0 && isnan(rpm1) && isnan(T1))
            fprintf(stderr, ", efficiency %.4f", eta);
        fputc('\n', stderr);
    }
    gb_recording_destroy(rec);
    return 0;
}

const gb_command gb_cmd_simulate = {
    .name = "simulate", .summary = "simulate the worm gear LP model (numerical bench)",
    .synopsis = "[options] -o OUT.h5|OUT.csv", .description = description, .options = options,
    .epilog = epilog, .run = run};
