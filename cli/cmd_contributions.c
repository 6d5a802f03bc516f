/* `gearbench contributions`: the force contributions of the LP model at one operating
 * point (paper section 5.3, Table 8, Figs. 26-27; README.md): per body and
 * direction, the mean and the sum of the first three mesh harmonics of the meshing,
 * viscous and friction forces, through the same chain as the validation's Index_TSA. */
#include "cli.h"
#include "model_options.h"

#include "gearbench/insights.h"
#include "gearbench/output.h"
#include "gearbench/results.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char description[] =
    "Simulate the worm gear LP model at one operating point and split the force on each\n"
    "body into the contributions of the equation of motion (paper Table 8):\n"
    "  mesh      K q                       elastic mesh force k_m delta v\n"
    "  viscous   alpha M qdot + beta K qdot   Rayleigh damping of the vibration\n"
    "  friction  K_f q = mu N t            sliding friction (docs/model.md: no z component)\n"
    "for the worm (x_w, y_w, z_w) and the gear (x_g, y_g, z_g). Each contribution is put\n"
    "through the measurement chain with the simulated tach_worm (TSA over whole worm\n"
    "revolutions, order spectrum), like the validation's Index_TSA: 'mean' is order 0\n"
    "(paper Fig. 26), 'harmonics' the sum of the amplitudes at orders Z_w, 2 Z_w, 3 Z_w\n"
    "(Fig. 27). Forces in N, as the body applies them to the mesh, damper and contact (the\n"
    "sense of the bearing forces): on average mesh + viscous + friction = -bearing.\n";

static const char epilog[] =
    "output: --json prints {\"gear\": {\"x\": {\"mesh\": {\"mean\": m, \"harmonics\": h},\n"
    "\"viscous\": {..}, \"friction\": {..}}, \"y\": .., \"z\": ..}, \"worm\": {..}} on stdout;\n"
    "-o writes FILE.json (the same document) or FILE.csv (body,direction,contribution,\n"
    "mean_N,harmonics_N,h1_N,h2_N,h3_N) instead of the table.\n"
    "\n"
    "Without --json or -o, a table like the paper's Figs. 26-27 goes to stdout.\n"
    "Example (shipped parameters, 1800 rpm as in the paper's Fig. 24; columns cut):\n"
    "  $ gearbench contributions --speed-rpm 1800\n"
    "  contributions at 1800 rpm, 8 N m, mu 0.05 (normal force total): TSA over 28 worm\n"
    "  revolutions, 1024 samples/rev, harmonics at orders 1, 2, 3\n"
    "            mean (N, paper Fig. 26)      | sum of 3 harmonics (N, Fig. 27) | ...\n"
    "  body dir   mesh     viscous   friction |   mesh    viscous   friction   | ...\n"
    "  worm x     16.753   -0.002141   9.4649 |   0.2689  0.2689    0.0001366  | ...\n"
    "  worm y    -177.91    0.022737   0.89128|   2.856   2.856     1.286e-05  | ...\n"
    "  worm z     65.039   -0.0083121  0      |   1.044   1.044     0          | ...\n"
    "  ... (gear rows: equal and opposite)\n"
    "  mean speed 1800 rpm; efficiency 0.63576 (mean output / input power 50.265 /\n"
    "  79.064 W); TE index 5.285e-08 m\n"
    "  $ gearbench contributions --set friction.normal_force=elastic --json -o c.csv\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, 65 solver or data failure, 66 parameter or\n"
    "surface file missing, 73 cannot create the output, 74 I/O error, 78 bad parameters\n";

typedef struct contrib_args {
    cli_model_options mo;
    long spr;
    cli_output out;
} contrib_args;

static const cli_option options[] = {
    CLI_INT("samples-per-rev", 0, contrib_args, spr, 8, 1L << 20, CLI_EVEN, "S",
            "angle-domain samples per worm revolution (default 1024)"),
    CLI_GROUP(contrib_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_GROUP(contrib_args, mo, cli_model_table, "", 0),
    CLI_END_OPTIONS
};

extern const gb_command gb_cmd_contributions;

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

static void print_table(const gb_params *p, const gb_contributions *c)
{
    printf("contributions at %.6g rpm, %.6g N m, mu %.6g (normal force %s): TSA over %zu worm "
           "revolutions, %zu samples/rev, harmonics at orders %zu, %zu, %zu\n",
           p->worm_speed_rad_s * 60.0 / (2.0 * M_PI), p->gear_torque_Nm, p->mu,
           p->normal_force == GB_NORMAL_ELASTIC ? "elastic" : "total", c->revolutions,
           c->samples_per_rev, c->mesh_order, 2 * c->mesh_order, 3 * c->mesh_order);
    printf("%-9s %-33s | %-33s | %s\n", "", "mean (N, paper Fig. 26)",
           "sum of 3 harmonics (N, Fig. 27)", "bearing (N)");
    printf("%-4s %-4s %10s %11s %10s | %10s %11s %10s | %10s %10s\n", "body", "dir", "mesh",
           "viscous", "friction", "mesh", "viscous", "friction", "mean", "Index_TSA");
    for (int b = 0; b < GB_CONTRIB_BODIES; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS; d++) {
            const gb_contrib_value *v = c->value[b][d];
            printf("%-4s %-4s %10.5g %11.5g %10.5g | %10.4g %11.4g %10.4g | %10.5g %10.4g\n",
                   gb_contrib_body_name(b), gb_contrib_dir_name(d), v[0].mean, v[1].mean,
                   v[2].mean, v[0].harmonics, v[1].harmonics, v[2].harmonics,
                   c->bearing_mean[b][d], c->bearing_index[b][d]);
        }
    printf("mean speed %.6g rpm; efficiency %.5g (mean output / input power %.5g / %.5g W); "
           "TE index %.4g m\n",
           c->mean_rpm, c->efficiency, c->power_out_W, c->power_in_W, c->te_index);
}

static int run(int argc, char **argv)
{
    const char *cmd = "contributions";
    contrib_args a = { .spr = 1024 };
    cli_model_options_init(&a.mo);
    int rc = cli_parse(&gb_cmd_contributions, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        return rc < 0 ? 0 : rc;
    }
    cli_model_options mo = a.mo;
    const char *output = a.out.path;
    int json = a.out.json;
    long spr = a.spr;
    if (output != NULL && !ends_with(output, ".json") && !ends_with(output, ".csv")) {
        cli_model_options_free(&mo);
        return cli_usage(cmd, "-o '%s': the output is FILE.json or FILE.csv", output);
    }
    gb_params p;
    rc = cli_model_params(cmd, &mo, &p);
    cli_model_options_free(&mo);
    if (rc != 0)
        return rc;
    if (output != NULL) {
        /* Refuse an uncreatable output before spending the simulation on it. */
        gb_atomic_file *probe = gb_atomic_open(output);
        if (probe == NULL)
            return cli_fail(cmd, gb_error_code(), NULL);
        gb_atomic_abort(probe);
    }
    gb_contrib_options opt;
    gb_contrib_options_init(&opt);
    opt.samples_per_rev = (size_t)spr;
    gb_contributions res;
    rc = gb_contributions_compute(&p, &opt, &res, NULL, cli_progress, (void *)cmd);
    if (rc != GB_OK)
        return cli_fail(cmd, rc, NULL);
    if (output != NULL && (rc = gb_contributions_write(&res, output)) != GB_OK)
        return cli_fail(cmd, rc, NULL);
    if (json)
        return cli_print_json(cmd, gb_contributions_json(&res));
    if (output == NULL)
        print_table(&p, &res);
    return cli_finish_stdout(cmd);
}

const gb_command gb_cmd_contributions = {
    .name = "contributions", .summary = "mesh / viscous / friction force contributions (paper Table 8)",
    .description = description, .options = options, .epilog = epilog, .run = run};
