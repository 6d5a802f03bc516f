/* `gearbench campbell`: the Campbell diagram of the LP model (docs/campbell.md) — its
 * natural frequencies over a worm speed range at each speed's operating point, the
 * order lines (mesh order Z_w and its harmonics, and the orders asked) and the speeds
 * where a line crosses a mode. The science is gb_campbell_compute (src/model). */
#include "cli.h"
#include "model_options.h"

#include "gearbench/model.h"
#include "gearbench/output.h"
#include "gearbench/results.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "The model's natural frequencies (as gearbench modes computes them) over a worm speed\n"
    "range, the order lines f = k rpm / 60 (the mesh order Z_w per worm revolution and its\n"
    "harmonics, and the orders asked) and the crossing speeds where a line meets a mode:\n"
    "the speeds at which a run-up excites that mode (k rpm / 60 = f_mode).\n"
    "\n"
    "What the modes depend on: the torque only (the static mesh compression sets the tangent\n"
    "mesh stiffness); the speed does not enter the model's mass or stiffness. So at a\n"
    "constant torque (operation.gear_torque_Nm, --torque-nm) the modes are the same at every\n"
    "speed and each crossing is rpm = 60 f / k exactly; with a torque law and a speed law\n"
    "(--torque-profile with --speed-profile) each speed takes the torque the run-up has when\n"
    "it first reaches that speed, and the crossings are found by bisection.\n";

static const char epilog[] =
    "output: a table of the modes and the crossings on stdout; --json prints {\"rpm\",\n"
    "\"torque_Nm\", \"depends_on\", \"torque_varies\", \"modes\": [{\"mode\", \"frequency_hz\",\n"
    "\"damping_ratio\", \"dof\"}], \"lines\": [{\"order\", \"harmonic\"}], \"crossings\":\n"
    "[{\"order\", \"harmonic\", \"mode\", \"dof\", \"rpm\", \"frequency_hz\", \"damping_ratio\",\n"
    "\"torque_Nm\"}]}; -o writes OUT.json (that document), OUT.csv (the crossings) or\n"
    "OUT.html (the diagram and the crossings on a self-contained page).\n"
    "\n"
    "examples:\n"
    "  $ gearbench campbell --rpm 600:30000 --harmonics 3\n"
    "  $ gearbench campbell --rpm 5000:7000 --set inertia.gear_inertia_kgm2=0.2 --json\n"
    "  $ gearbench campbell --rpm 600:3000 --speed-profile ramp:600:3000:10 \\\n"
    "        --torque-profile ramp:2:12:10 -o campbell.html\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, 65 no operating point or solver failure, 66\n"
    "parameter, surface or law file missing, 73 cannot create the output, 74 I/O error,\n"
    "78 bad parameters\n";

typedef struct campbell_args {
    cli_model_options mo;
    cli_laws laws;
    const char *rpm;
    cli_list orders;
    long harmonics;
    size_t speeds;
    cli_output out;
} campbell_args;

static const cli_option options[] = {
    CLI_STRING("rpm", 0, campbell_args, rpm, "A:B",
               "the worm speed range, rpm, 0 < A < B <= 30000 (required)"),
    CLI_LIST("orders", campbell_args, orders, "LIST",
             "more order lines, per worm revolution, comma-separated (e.g. 1,2,3.57)"),
    CLI_INT("harmonics", 0, campbell_args, harmonics, 0, 64, 0, "N",
            "mesh harmonics h Z_w, h = 1..N (default 3; 0: only --orders)"),
    CLI_SIZE("speeds", 0, campbell_args, speeds, 2, 100000, "N",
             "speed grid points over A:B (default 201)"),
    CLI_GROUP(campbell_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_GROUP(campbell_args, mo, cli_model_table, "", 0xbu),  /* --params --set --torque-nm */
    CLI_GROUP(campbell_args, laws, cli_law_table, "", 0),
    CLI_END_OPTIONS
};

extern const gb_command gb_cmd_campbell;

/* "A:B" -> two numbers; 64 with the message when it is not that */
static int parse_range(const char *cmd, const char *s, double *a, double *b)
{
    const char *colon = strchr(s, ':');
    char *end;
    if (colon != NULL) {
        errno = 0;
        *a = strtod(s, &end);
        if (end == colon && errno == 0) {
            *b = strtod(colon + 1, &end);
            if (*end == '\0' && colon[1] != '\0' && errno == 0 && isfinite(*a) && isfinite(*b)) {
                if (!(*a > 0.0) || !(*b > *a) || *b > 30000.0)
                    return cli_usage(cmd, "--rpm: '%s': need 0 < A < B <= 30000 rpm", s);
                return 0;
            }
        }
    }
    return cli_usage(cmd, "--rpm: '%s' is not A:B (two speeds in rpm)", s);
}

/* the index of the first asked order line (the mesh harmonics come first) */
static size_t o_asked(const gb_campbell *c)
{
    size_t k = 0;
    while (k < c->n_lines && c->lines[k].harmonic > 0)
        k++;
    return k;
}

static void print_text(const gb_campbell *c, const gb_params *p)
{
    const size_t ns = c->n_speeds, nm = c->n_modes;
    printf("campbell: %g to %g rpm, %zu speeds, ", c->rpm[0], c->rpm[ns - 1], ns);
    if (c->torque_varies)
        printf("torque %g to %g N m along the laws\n", c->torque_Nm[0], c->torque_Nm[ns - 1]);
    else
        printf("%g N m (the modes depend on the torque only: the same at every speed)\n",
               c->torque_Nm[0]);
    printf("mode  frequency_hz%s  damping_ratio  dof\n", c->torque_varies ? " (first..last)" : "");
    for (size_t j = 0; j < nm; j++) {
        if (c->torque_varies)
            printf("%5zu  %8.1f..%-8.1f  %13.3f  %s\n", j + 1, c->frequency_hz[j],
                   c->frequency_hz[(ns - 1) * nm + j], c->damping_ratio[j], c->dof[j]);
        else
            printf("%5zu  %12.1f  %13.3f  %s\n", j + 1, c->frequency_hz[j], c->damping_ratio[j],
                   c->dof[j]);
    }
    printf("order lines (per worm revolution, Z_w = %d):", p->worm_starts);
    for (size_t l = 0; l < c->n_lines; l++)
        printf(" %g%s", c->lines[l].order, c->lines[l].harmonic ? "" : "*");
    printf("%s\n", c->n_lines > (size_t)o_asked(c) ? "" : "  (* asked)");
    if (c->n_crossings == 0) {
        printf("no crossing in the range\n");
        return;
    }
    printf("crossings (order rpm / 60 = f_mode):\n");
    printf("    order  harmonic  mode  dof          rpm  frequency_hz  damping_ratio\n");
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        printf("%9g  %8d  %4zu  %-7s  %9.2f  %12.3f  %13.3f\n", c->lines[x->line].order,
               c->lines[x->line].harmonic, x->mode + 1, x->dof, x->rpm, x->frequency_hz,
               x->damping_ratio);
    }
}

static int run(int argc, char **argv)
{
    const char *cmd = "campbell";
    campbell_args a = { .harmonics = 3, .speeds = 201 };
    cli_model_options_init(&a.mo);
    int rc = cli_parse(&gb_cmd_campbell, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        cli_list_free(&a.orders);
        return rc < 0 ? 0 : rc;
    }
    double orders[64];
    size_t n_orders = a.orders.n;
    double lo = 0, hi = 0;
    gb_params p;
    gb_model *m = NULL;
    gb_campbell *c = NULL;
    if (a.rpm == NULL) {
        rc = cli_usage(cmd, "no speed range: give --rpm A:B");
        goto done;
    }
    if ((rc = parse_range(cmd, a.rpm, &lo, &hi)) != 0)
        goto done;
    if (n_orders > 64) {
        rc = cli_usage(cmd, "--orders: %zu orders (at most 64)", n_orders);
        goto done;
    }
    for (size_t i = 0; i < n_orders; i++) {
        char *end;
        errno = 0;
        orders[i] = strtod(a.orders.items[i], &end);
        if (*end != '\0' || errno != 0 || !(orders[i] > 0.0 && orders[i] <= 1e4)) {
            rc = cli_usage(cmd, "--orders: '%s' is not an order in (0, 10000]", a.orders.items[i]);
            goto done;
        }
    }
    if (a.harmonics == 0 && n_orders == 0) {
        rc = cli_usage(cmd, "no order lines: --harmonics 0 needs --orders");
        goto done;
    }
    if ((rc = cli_model_params(cmd, &a.mo, &p)) != 0)
        goto done;
    if ((rc = cli_laws_apply(cmd, &a.laws, &a.mo, &p)) != 0)
        goto done;
    if ((m = gb_model_create(&p)) == NULL) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    const gb_campbell_options o = { .rpm_min = lo, .rpm_max = hi, .n_speeds = a.speeds,
                                    .orders = orders, .n_orders = n_orders,
                                    .harmonics = (int)a.harmonics };
    if (gb_campbell_compute(m, &o, &c) != GB_OK) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (a.out.path != NULL && gb_campbell_write(c, a.out.path, NULL) != GB_OK) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (a.out.json) {
        json_t *doc = gb_campbell_json(c);
        rc = doc == NULL ? cli_fail(cmd, GB_ENOMEM, "out of memory") : cli_print_json(cmd, doc);
        goto done;
    }
    if (a.out.path == NULL) {
        print_text(c, &p);
        rc = cli_finish_stdout(cmd);
    } else {
        fprintf(stderr, "gearbench %s: %zu crossings -> %s\n", cmd, c->n_crossings, a.out.path);
    }
done:
    gb_campbell_destroy(c);
    gb_model_destroy(m);
    cli_model_options_free(&a.mo);
    cli_list_free(&a.orders);
    return rc;
}

const gb_command gb_cmd_campbell = {
    .name = "campbell", .summary = "Campbell diagram: the model's modes over speed, order lines, crossings",
    .synopsis = "--rpm A:B [--orders LIST] [--harmonics N] [model options] [--json] [-o OUT.json|.csv|.html]",
    .description = description, .options = options, .epilog = epilog, .run = run};
