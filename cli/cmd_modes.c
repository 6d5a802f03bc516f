/* `gearbench modes`: natural frequencies, Rayleigh damping ratios and dominant DOFs of the
 * LP model linearised at its mean operating point (docs/model.md), and the largest
 * stable step of the paper's RK4 integrator for the same linearisation. */
#include "cli.h"
#include "model_options.h"

#include "gearbench/model.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char description[] =
    "Solve K phi = omega^2 M phi (LAPACK dsygv) for the 8-DOF worm gear model at its mean\n"
    "operating point: the statics under the load, with the tangent mesh stiffness\n"
    "d(k_m delta)/d delta averaged over the pitch. For each mode: the undamped natural\n"
    "frequency, the Rayleigh damping ratio alpha/(2 omega) + beta omega/2 (above 1: an\n"
    "overdamped mode) and the DOF with the largest kinetic-energy share (x_w, y_w, z_w,\n"
    "theta_w, x_g, y_g, z_g, theta_g). Also the largest stable step of the classical RK4\n"
    "integrator on the linearised, damped system with friction (eigenvalues by dgeev).\n";

static const char epilog[] =
    "output: --json prints {\"modes\": [{\"frequency_hz\", \"damping_ratio\", \"dof\",\n"
    "\"shape\": [8]}], \"speed_rpm\", \"torque_Nm\", \"mesh_force_N\",\n"
    "\"mesh_stiffness_N_per_m\" (tangent), \"rk4_max_step_s\"}.\n"
    "\n"
    "example (the shipped parameters, paper Tables 3 and 7):\n"
    "  $ gearbench modes\n"
    "  mode  frequency_hz  damping_ratio  dof\n"
    "      1        1149.0          1.805  theta_g\n"
    "      2        1677.6          2.635  z_g\n"
    "      3        1677.6          2.635  x_g\n"
    "      4        1728.5          2.715  y_w\n"
    "      5        1779.4          2.795  z_w\n"
    "      6        1779.4          2.795  x_w\n"
    "      7        7296.4         11.461  theta_g\n"
    "      8       15254.6         23.962  theta_w\n"
    "  at 1200 rpm, 8 N m: mesh force 190.1 N, tangent mesh stiffness 4.69e+08 N/m\n"
    "  largest stable rk4 step: 6.06e-07 s\n"
    "  $ gearbench modes --set damping.beta_s=1e-5 --json\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, 65 no operating point or solver failure,\n"
    "66 parameter or surface file missing, 74 I/O error, 78 bad parameters\n";

typedef struct modes_args {
    cli_model_options mo;
    int shapes;
    cli_output out;
} modes_args;

static const cli_option options[] = {
    CLI_FLAG("shapes", 0, modes_args, shapes, "also print the mass-normalised mode shapes"),
    CLI_GROUP(modes_args, out, cli_output_table, "", CLI_OUTPUT_JSON),
    CLI_GROUP(modes_args, mo, cli_model_table, "", 0),
    CLI_END_OPTIONS
};

extern const gb_command gb_cmd_modes;

static json_t *number_or_null(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

static int run(int argc, char **argv)
{
    const char *cmd = "modes";
    modes_args a = { .shapes = 0 };
    cli_model_options_init(&a.mo);
    int rc = cli_parse(&gb_cmd_modes, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        return rc < 0 ? 0 : rc;
    }
    cli_model_options mo = a.mo;
    int json = a.out.json, shapes = a.shapes;
    gb_params p;
    rc = cli_model_params(cmd, &mo, &p);
    cli_model_options_free(&mo);
    if (rc != 0)
        return rc;
    gb_model *m = gb_model_create(&p);
    if (m == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    gb_mode modes[GB_NDOF];
    size_t n = 0;
    double force = 0.0, hmax = NAN;
    double q[GB_NDOF];
    if ((rc = gb_model_modes(m, modes, &n)) != GB_OK ||
        (rc = gb_model_statics(m, q, &force, NULL)) != GB_OK ||
        (rc = gb_model_rk4_check(m, 1e-300, &hmax, NULL, 0)) != GB_OK) {
        gb_model_destroy(m);
        return cli_fail(cmd, rc, NULL);
    }
    double v[GB_NDOF], delta = 0.0;
    gb_model_mesh_vector(m, v);
    for (int i = 0; i < GB_NDOF; i++)
        delta += v[i] * q[i];
    double ktan;
    gb_model_mean_stiffness(m, delta, &ktan); /* what the modes linearise with */
    gb_model_destroy(m);
    double rpm = p.worm_speed_rad_s * 60.0 / (2.0 * M_PI);
    if (json) {
        json_t *doc = json_object(), *arr = json_array();
        for (size_t k = 0; k < n; k++) {
            json_t *o = json_object();
            gb_json_set(o, "frequency_hz", number_or_null(modes[k].frequency_hz));
            gb_json_set(o, "damping_ratio", number_or_null(modes[k].damping_ratio));
            gb_json_set(o, "dof", gb_json_text(modes[k].dof));
            gb_json_set(o, "shape", gb_json_doubles(modes[k].shape, GB_NDOF));
            json_array_append_new(arr, o);
        }
        gb_json_set(doc, "modes", arr);
        gb_json_set(doc, "speed_rpm", json_real(rpm));
        gb_json_set(doc, "torque_Nm", json_real(p.gear_torque_Nm));
        gb_json_set(doc, "mesh_force_N", json_real(force));
        gb_json_set(doc, "mesh_stiffness_N_per_m", json_real(ktan));
        gb_json_set(doc, "rk4_max_step_s", number_or_null(hmax));
        return cli_print_json(cmd, doc);
    }
    printf("mode  frequency_hz  damping_ratio  dof\n");
    for (size_t k = 0; k < n; k++)
        printf("%5zu  %12.1f  %13.3f  %s\n", k + 1, modes[k].frequency_hz, modes[k].damping_ratio,
               modes[k].dof);
    if (shapes) {
        printf("\nmass-normalised shapes (columns x_w y_w z_w theta_w x_g y_g z_g theta_g)\n");
        for (size_t k = 0; k < n; k++) {
            printf("%5zu ", k + 1);
            for (int i = 0; i < GB_NDOF; i++)
                printf(" %10.3e", modes[k].shape[i]);
            printf("\n");
        }
    }
    printf("at %g rpm, %g N m: mesh force %.4g N, tangent mesh stiffness %.3g N/m\n", rpm,
           p.gear_torque_Nm, force, ktan);
    printf("largest stable rk4 step: %.3g s\n", hmax);
    return cli_finish_stdout(cmd);
}

const gb_command gb_cmd_modes = {
    .name = "modes", .summary = "natural frequencies and damping of the LP model",
    .description = description, .options = options, .epilog = epilog, .run = run};
