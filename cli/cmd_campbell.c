/* `gearbench campbell`: the Campbell diagram of the LP model (docs/campbell.md) — its
 * natural frequencies over a worm speed range at each speed's operating point, the
 * order lines (mesh order Z_w and its harmonics, and the orders asked) and the speeds
 * where a line crosses a mode. The science is gb_campbell_compute (src/model). */
#include "cli.h"
#include "model_options.h"
#include "tach_cli.h"

#include "gearbench/campbell_bench.h"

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
    "it first reaches that speed, and the crossings are found by bisection.\n"
    "\n"
    "--recording REC --tach CH draws the bench's rpm-frequency map (waterfall, as\n"
    "`gearbench ordermap --frequency` computes it) of a run-up underneath, on the same axes\n"
    "(the speed range from the recording unless --rpm is given; the tach is taken as the\n"
    "worm shaft), and lists beside each crossing the bench's resonance speed: the speed bin\n"
    "of the map's largest amplitude along that order line within --peak-window of the\n"
    "crossing speed (docs/campbell.md). A recording whose speed does not sweep is refused.\n";

static const char epilog[] =
    "output: a table of the modes and the crossings on stdout; --json prints {\"rpm\",\n"
    "\"torque_Nm\", \"depends_on\", \"torque_varies\", \"modes\": [{\"mode\", \"frequency_hz\",\n"
    "\"damping_ratio\", \"dof\"}], \"lines\": [{\"order\", \"harmonic\"}], \"crossings\":\n"
    "[{\"order\", \"harmonic\", \"mode\", \"dof\", \"rpm\", \"frequency_hz\", \"damping_ratio\",\n"
    "\"torque_Nm\"}]}; -o writes OUT.json (that document), OUT.csv (the crossings) or\n"
    "OUT.html (the diagram and the crossings on a self-contained page). With --recording the\n"
    "document adds \"bench\" (the map's source, tach, channels, speed bins, resolution) and\n"
    "each crossing a \"bench\" list (per channel: \"rpm\", \"frequency_hz\", \"amplitude\",\n"
    "\"local_maximum\", \"rpm_difference\", \"window_rpm\"); the CSV adds bench_* columns,\n"
    "one row per crossing and channel; the page draws the map under the diagram.\n"
    "\n"
    "examples:\n"
    "  $ gearbench campbell --rpm 600:30000 --harmonics 3\n"
    "  $ gearbench campbell --rpm 5000:7000 --set inertia.gear_inertia_kgm2=0.2 --json\n"
    "  $ gearbench campbell --rpm 600:3000 --speed-profile ramp:600:3000:10 \\\n"
    "        --torque-profile ramp:2:12:10 -o campbell.html\n"
    "  $ gearbench campbell --recording runup.h5 --tach tach_worm --channel acc_1 -o campbell.html\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, a --rpm range outside the recording's, 65 no operating\n"
    "point or solver failure, a recording that is not a run-up, 66\n"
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
    const char *recording;     /* the bench map underneath */
    tach_cli t;
    read_cli r;
    cli_list channel;
    double map_resolution, rpm_step, peak_window_pct;
} campbell_args;

static const cli_option options[] = {
    CLI_STRING("rpm", 0, campbell_args, rpm, "A:B",
               "the worm speed range, rpm, 0 < A < B <= 30000 (required without --recording; with "
               "it, default: the recording's)"),
    CLI_LIST("orders", campbell_args, orders, "LIST",
             "more order lines, per worm revolution, comma-separated (e.g. 1,2,3.57)"),
    CLI_INT("harmonics", 0, campbell_args, harmonics, 0, 64, 0, "N",
            "mesh harmonics h Z_w, h = 1..N (default 3; 0: only --orders)"),
    CLI_SIZE("speeds", 0, campbell_args, speeds, 2, 100000, "N",
             "speed grid points over A:B (default 201)"),
    CLI_GROUP(campbell_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_FILE),
    CLI_GROUP(campbell_args, mo, cli_model_table, "", 0xbu),  /* --params --set --torque-nm */
    CLI_GROUP(campbell_args, laws, cli_law_table, "", 0),
    CLI_SECTION("the bench map underneath (docs/campbell.md)"),
    CLI_PATH("recording", 0, campbell_args, recording, "REC",
             "a run-up recording: its rpm-frequency map drawn under the diagram (needs --tach)"),
    CLI_LIST("channel", campbell_args, channel, "NAME",
             "the channel(s) mapped, comma-separated (default: every channel but the tach channels)"),
    CLI_DOUBLE("map-resolution", 0, campbell_args, map_resolution, 0.0, 1e9, CLI_LO_OPEN, "HZ",
               "the map's frequency resolution (default: frames of 4096 samples)"),
    CLI_DOUBLE("rpm-step", 0, campbell_args, rpm_step, 0.0, 1e9, CLI_LO_OPEN, "RPM",
               "the map's speed bin width (default: about 50 bins over the range)"),
    CLI_DOUBLE("peak-window", 0, campbell_args, peak_window_pct, 0.0, 100.0, CLI_LO_OPEN | CLI_HI_OPEN, "PCT",
               "the bench peak's search either side of a crossing speed, % of it (default 15)"),
    CLI_GROUP(campbell_args, t, tach_cli_table, "", 0),
    CLI_GROUP(campbell_args, r, read_cli_table, "", 0),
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

static void print_bench(const gb_campbell *c, const gb_campbell_bench *b)
{
    const gb_ordermap_result *r = b->map;
    printf("bench map: '%s' against tach '%s', %zu speed bins of %g rpm from %.1f to %.1f rpm, resolution %g Hz\n",
           b->source, b->tach, r->n_rpm, r->rpm_step, r->rpm[0], r->rpm[r->n_rpm - 1],
           r->fs / (double)r->frame_len);
    if (c->n_crossings == 0)
        return;
    printf("bench resonance speeds (the largest amplitude along the order line within %g %% of the crossing):\n",
           100.0 * b->peak_window);
    printf("    order  mode  channel           model_rpm    bench_rpm  bench-model    amplitude\n");
    for (size_t k = 0; k < c->n_crossings; k++) {
        const gb_campbell_crossing *x = &c->crossings[k];
        for (size_t ch = 0; ch < r->n_channels; ch++) {
            const gb_campbell_bench_peak *q = &b->peaks[k * r->n_channels + ch];
            if (!q->found) {
                printf("%9g  %4zu  %-16s %10.2f  outside the map\n", c->lines[x->line].order, x->mode + 1,
                       r->channels[ch].name, x->rpm);
                continue;
            }
            printf("%9g  %4zu  %-16s %10.2f  %11.2f  %11.2f  %11.5g %s%s\n", c->lines[x->line].order, x->mode + 1,
                   r->channels[ch].name, x->rpm, q->rpm, q->rpm - x->rpm, q->amplitude, r->channels[ch].unit,
                   q->local_maximum ? "" : "  (no resonance: the largest value on the window's edge or under 3 dB above it)");
        }
    }
}

static void free_args(campbell_args *a)
{
    cli_model_options_free(&a->mo);
    cli_list_free(&a->orders);
    cli_list_free(&a->channel);
    read_cli_free(&a->r);
}

/* the bench map's options and checks; 0 or the exit code (printed) */
static int bench_check(const char *cmd, const campbell_args *a)
{
    const int any = a->t.channel != NULL || a->t.set != 0 || a->channel.n > 0 || a->map_resolution > 0.0 ||
                    a->rpm_step > 0.0 || a->peak_window_pct != 15.0 || a->r.set != 0;
    if (a->recording == NULL)
        return any ? cli_usage(cmd, "--tach, --channel, --map-resolution, --rpm-step, --peak-window and the "
                                    "recording options need --recording REC")
                   : 0;
    if (a->t.channel == NULL)
        return cli_usage(cmd, "--recording needs the reference: give --tach CH (or --edges CH, --angle CH) on "
                              "the worm shaft");
    int rc = tach_cli_check(cmd, &a->t);
    return rc != 0 ? rc : read_cli_check(cmd, &a->r);
}

static int run_bench(const char *cmd, const campbell_args *a, gb_campbell_bench **out)
{
    gb_campbell_bench_options bo;
    gb_campbell_bench_options_init(&bo);
    tach_cli_to_chain(&a->t, &bo.map.chain);
    bo.map.chain.channels = (const char *const *)a->channel.items;
    bo.map.chain.n_channels = a->channel.n;
    bo.map.chain.from_s = a->r.from_s;
    bo.map.chain.to_s = a->r.to_s;
    bo.map.resolution_hz = a->map_resolution;
    bo.map.rpm_step = a->rpm_step;
    bo.peak_window = a->peak_window_pct / 100.0;
    gb_read_options ro;
    read_cli_to_options(&a->r, &ro);
    *out = gb_campbell_bench_run(a->recording, &ro, &bo);
    if (*out != NULL)
        return 0;
    if (a->t.ppr == 0 && gb_error_code() == GB_EINVAL && strstr(gb_error_message(), "has no ppr attribute"))
        return cli_usage(cmd, "tach channel '%s' has no ppr attribute: give --ppr N", a->t.channel);
    return cli_fail(cmd, gb_error_code(), NULL);
}

static int run(int argc, char **argv)
{
    const char *cmd = "campbell";
    campbell_args a = { .harmonics = 3, .speeds = 201, .peak_window_pct = 15.0 };
    cli_model_options_init(&a.mo);
    tach_cli_init(&a.t, "");
    read_cli_init(&a.r);
    int rc = cli_parse(&gb_cmd_campbell, argc, argv, &a);
    if (rc != 0) {
        free_args(&a);
        return rc < 0 ? 0 : rc;
    }
    double orders[64];
    size_t n_orders = a.orders.n;
    double lo = 0, hi = 0;
    gb_params p;
    gb_model *m = NULL;
    gb_campbell *c = NULL;
    gb_campbell_bench *bench = NULL;
    if ((rc = bench_check(cmd, &a)) != 0)
        goto done;
    if (a.rpm == NULL && a.recording == NULL) {
        rc = cli_usage(cmd, "no speed range: give --rpm A:B (or --recording REC --tach CH)");
        goto done;
    }
    if (a.rpm != NULL && (rc = parse_range(cmd, a.rpm, &lo, &hi)) != 0)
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
    if (a.recording != NULL) {
        if ((rc = run_bench(cmd, &a, &bench)) != 0)
            goto done;
        double mlo, mhi;
        gb_campbell_bench_range(bench, &mlo, &mhi);
        if (a.rpm != NULL && (hi < mlo || lo > mhi)) {
            rc = cli_usage(cmd, "--rpm %g:%g is outside the speeds of '%s' (its map's bins span %.6g to %.6g rpm): "
                                "give a range that overlaps them, or leave --rpm out", lo, hi, a.recording, mlo, mhi);
            goto done;
        }
        if (a.rpm == NULL) {
            lo = mlo;
            hi = mhi;
            if (hi > 30000.0) {
                rc = cli_usage(cmd, "the speeds of '%s' reach %.6g rpm, above the diagram's 30000: give --rpm A:B",
                               a.recording, hi);
                goto done;
            }
        }
    }
    const gb_campbell_options o = { .rpm_min = lo, .rpm_max = hi, .n_speeds = a.speeds,
                                    .orders = orders, .n_orders = n_orders,
                                    .harmonics = (int)a.harmonics };
    if (gb_campbell_compute(m, &o, &c) != GB_OK || (bench != NULL && gb_campbell_bench_peaks(bench, c) != GB_OK)) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (a.out.path != NULL && (bench != NULL ? gb_campbell_bench_write(c, bench, a.out.path, NULL)
                                             : gb_campbell_write(c, a.out.path, NULL)) != GB_OK) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (a.out.json) {
        json_t *doc = bench != NULL ? gb_campbell_bench_json(c, bench) : gb_campbell_json(c);
        rc = doc == NULL ? cli_fail(cmd, GB_ENOMEM, "out of memory") : cli_print_json(cmd, doc);
        goto done;
    }
    if (a.out.path == NULL) {
        print_text(c, &p);
        if (bench != NULL)
            print_bench(c, bench);
        rc = cli_finish_stdout(cmd);
    } else {
        fprintf(stderr, "gearbench %s: %zu crossings -> %s\n", cmd, c->n_crossings, a.out.path);
    }
done:
    gb_campbell_bench_destroy(bench);
    gb_campbell_destroy(c);
    gb_model_destroy(m);
    free_args(&a);
    return rc;
}

const gb_command gb_cmd_campbell = {
    .name = "campbell", .summary = "Campbell diagram: the model's modes over speed, order lines, crossings",
    .synopsis = "--rpm A:B | --recording REC --tach CH [--channel NAME] [--orders LIST] [--harmonics N] "
                "[model options] [--json] [-o OUT.json|.csv|.html]",
    .description = description, .options = options, .epilog = epilog, .run = run};
