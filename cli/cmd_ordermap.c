/* `gearbench ordermap`: the rpm-order map (or, with --frequency, the rpm-frequency map)
 * of every selected channel over a run-up, a coast-down or any speed law
 * (docs/orders.md): the chain's angle-domain signals, Hann frames of whole
 * revolutions, peak amplitudes power averaged per speed bin. */
#include "angle_cli.h"
#include "cli.h"

#include "gearbench/ordermap_report.h"
#include "gearbench/ordermap_run.h"
#include "gearbench/version.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "The rpm-order map of each channel against the reference tach CH: the channels are "
    "resampled at uniform angles of its shaft over the whole revolutions the record "
    "holds, whatever the speed law (the anti-aliasing is in orders, docs/angle.md), cut "
    "into Hann-windowed frames of W = 1/resolution whole revolutions (overlap 50 %), "
    "each frame's spectrum read as single-sided PEAK amplitudes in the channel's unit "
    "(the Hann coherent gain corrected), and the frames of each speed bin power "
    "averaged. The angle grid is sized so that nothing folds onto the map's orders at "
    "the slowest speed of each part of the record (docs/orders.md); --samples-per-rev S "
    "sets the least number of its points per revolution.\n"
    "\n"
    "--frequency gives the rpm-frequency map (waterfall) instead: frames of the time "
    "signal itself, --resolution then in Hz, each frame placed at the shaft speed at its "
    "centre. docs/orders.md has the definitions.\n";

static const char epilog[] =
    "output: a summary on stdout; --json prints {\"rpm\": [bin centres], \"orders\": [order\n"
    "axis] (--frequency: \"frequency_hz\"), \"channels\": {NAME: {\"unit\", \"amplitude\": [[one\n"
    "row per rpm bin, one value per order]]}}, \"amplitude\": \"peak\", \"averaging\": \"power\",\n"
    "\"frames_per_bin\", ...}; -o FILE.json|.csv|.h5|.html writes the map (the page draws\n"
    "each channel's map as a colour image with axes, colour bar and order lines).\n"
    "\n"
    "examples:\n"
    "  gearbench ordermap runup.h5 --tach tach_worm --orders-max 40 -o map.html\n"
    "  gearbench ordermap runup.h5 --tach tach_worm --resolution 0.1 --rpm-step 25 --json\n"
    "  gearbench ordermap runup.h5 --tach tach_worm --frequency --resolution 5 --max-frequency 2000\n"
    "\n"
    "exit codes: 0 ok, 64 bad option, unknown channel or tach, 65 bad data (no pulses, fewer\n"
    "revolutions than one frame, NaN), 66 missing input, 73 cannot create the output.\n";

typedef struct ordermap_args {
    angle_args a;              /* first: the angle table's offsets are from here */
    double orders_max, resolution, rpm_step, overlap_pct, max_frequency;
    int frequency;
    int have_resolution;
} ordermap_args;

static int resolution_given(void *base, const cli_option *o, const char *name, const char *arg)
{
    ((ordermap_args *)base)->have_resolution = 1;
    return GB_OK;
}

#define ORDERMAP_ANGLE (ANGLE_OPT_ALWAYS | ANGLE_OPT_OUTPUT | ANGLE_OPT_JOBS)
static const cli_option options[] = {
    CLI_SECTION("the map (docs/orders.md)"),
    CLI_DOUBLE("orders-max", 0, ordermap_args, orders_max, 0.0, 1e6, CLI_LO_OPEN, "K",
               "the highest order of the map (default 50)"),
    CLI_DOUBLE("resolution", 0, ordermap_args, resolution, 0.0, 1e9, CLI_LO_OPEN, "ORDERS",
               "order resolution 1/W for frames of W whole revolutions (default 0.25); with "
               "--frequency, in Hz (default: frames of 4096 samples)", .fn = resolution_given),
    CLI_DOUBLE("rpm-step", 0, ordermap_args, rpm_step, 0.0, 1e9, CLI_LO_OPEN, "RPM",
               "speed bin width (default: about 50 bins over the range, at least one frame's "
               "speed change)"),
    CLI_DOUBLE("overlap", 0, ordermap_args, overlap_pct, 0.0, 95.0, 0, "PCT",
               "overlap of successive frames in % (default 50)"),
    CLI_FLAG("frequency", 0, ordermap_args, frequency, "the rpm-frequency map (waterfall) instead"),
    CLI_DOUBLE("max-frequency", 0, ordermap_args, max_frequency, 0.0, 1e9, CLI_LO_OPEN, "HZ",
               "with --frequency: the highest frequency (default fs/2)"),
    CLI_INCLUDE(angle_cli_table, ORDERMAP_ANGLE),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("REC", ordermap_args, a.rec, 0, "no recording given", "the time recording"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_ordermap;

static int check_args(const ordermap_args *o)
{
    const angle_args *a = &o->a;
    if (o->frequency && a->have_spr)
        return cli_usage("ordermap", "--samples-per-rev applies to the order map, not to --frequency");
    if (!o->frequency && o->max_frequency > 0.0)
        return cli_usage("ordermap", "--max-frequency needs --frequency");
    if (!o->frequency && o->have_resolution) {
        double w = 1.0 / o->resolution;
        if (o->resolution > 1.0 || fabs(w - floor(w + 0.5)) > 1e-9 * w)
            return cli_usage("ordermap", "--resolution %g is not 1/W orders for a whole number W of "
                                         "revolutions (1, 0.5, 0.25, 0.2, 0.1, ...)", o->resolution);
    }
    if (!o->frequency && a->have_spr && !(o->orders_max < (double)a->samples_per_rev / 2.0))
        return cli_usage("ordermap", "--orders-max %g is not below S/2 = %ld", o->orders_max,
                         a->samples_per_rev / 2);
    if (a->output != NULL)
        return angle_check_output("ordermap", a);
    return 0;
}

static void print_summary(const gb_ordermap_result *r, const char *tach, const char *output)
{
    printf("%s map of %zu channel%s against tach '%s': %zu speed bins from %.1f to %.1f rpm (step %g rpm), ",
           r->frequency ? "rpm-frequency" : "rpm-order", r->n_channels, r->n_channels == 1 ? "" : "s", tach,
           r->n_rpm, r->rpm[0], r->rpm[r->n_rpm - 1], r->rpm_step);
    if (r->frequency)
        printf("%zu lines to %g Hz (resolution %g Hz)\n", r->n_axis, r->axis[r->n_axis - 1],
               r->fs / (double)r->frame_len);
    else
        printf("orders 0 to %g (resolution 1/%zu), %zu revolutions of %zu samples\n", r->axis[r->n_axis - 1],
               r->window_revs, r->revolutions, r->samples_per_rev);
    printf("%zu frames, Hann, %g %% overlap; amplitudes single-sided peak, power averaged per bin\n", r->n_frames,
           100.0 * r->overlap);
    for (size_t c = 0; c < r->n_channels; c++) {
        double best = -1.0;
        size_t bb = 0, bj = 0;
        for (size_t b = 0; b < r->n_rpm; b++)
            for (size_t j = 1; j < r->n_axis; j++)
                if (r->channels[c].amplitude[b * r->n_axis + j] > best) {
                    best = r->channels[c].amplitude[b * r->n_axis + j];
                    bb = b;
                    bj = j;
                }
        printf("  %s: largest %.6g %s at %s %g, %.1f rpm\n", r->channels[c].name, best, r->channels[c].unit,
               r->frequency ? "frequency (Hz)" : "order", r->axis[bj], r->rpm[bb]);
    }
    if (output != NULL)
        printf("-> '%s'\n", output);
}

static int run_ordermap(int argc, char **argv)
{
    ordermap_args o;
    memset(&o, 0, sizeof o);
    o.orders_max = 50.0;
    o.resolution = 0.25;
    o.overlap_pct = 50.0;
    int rc = angle_parse(&gb_cmd_ordermap, argc, argv, ORDERMAP_ANGLE | ANGLE_OPT_TACH_REQUIRED, &o.a);
    if (rc == 0)
        rc = check_args(&o);
    if (rc == 0)
        rc = angle_check_ppr("ordermap", &o.a);
    if (rc != 0) {
        angle_args_free(&o.a);
        return rc < 0 ? 0 : rc;
    }
    gb_ordermap_run_options mo;
    gb_ordermap_run_options_init(&mo);
    tach_cli_to_chain(&o.a.t, &mo.chain);
    mo.chain.samples_per_rev = o.a.have_spr ? (size_t)o.a.samples_per_rev : 0;
    mo.chain.channels = (const char *const *)o.a.channels;
    mo.chain.n_channels = o.a.n_channels;
    mo.chain.from_s = o.a.r.from_s;
    mo.chain.to_s = o.a.r.to_s;
    mo.orders_max = o.orders_max;
    mo.overlap = o.overlap_pct / 100.0;
    mo.rpm_step = o.rpm_step;
    mo.frequency = o.frequency;
    if (o.frequency)
        mo.resolution_hz = o.have_resolution ? o.resolution : 0.0;
    else
        mo.resolution = o.resolution;
    mo.max_frequency_hz = o.max_frequency;
    mo.threads = (int)o.a.jobs;
    gb_read_options ro;
    read_cli_to_options(&o.a.r, &ro);
    gb_ordermap_result *r = gb_ordermap_run_file(o.a.rec, &ro, &mo);
    if (r == NULL) {
        if (o.a.t.ppr == 0 && gb_error_code() == GB_EINVAL && strstr(gb_error_message(), "has no ppr attribute"))
            rc = cli_usage("ordermap", "tach channel '%s' has no ppr attribute: give --ppr N", o.a.tach);
        else
            rc = cli_fail("ordermap", gb_error_code(), NULL);
    }
    if (rc == 0 && o.a.output != NULL) {
        char tool[64];
        snprintf(tool, sizeof tool, "gearbench %s", gb_version());
        if (gb_ordermap_write(r, o.a.output, o.a.tach, NULL, tool, NULL) != GB_OK)
            rc = cli_fail("ordermap", gb_error_code(), NULL);
    }
    if (rc == 0) {
        if (o.a.json) {
            rc = cli_print_json("ordermap", gb_ordermap_json(r, o.a.tach));
        } else {
            print_summary(r, o.a.tach, o.a.output);
            rc = cli_finish_stdout("ordermap");
        }
    }
    gb_ordermap_result_destroy(r);
    angle_args_free(&o.a);
    return rc;
}

const gb_command gb_cmd_ordermap = {
    .name = "ordermap", .summary = "rpm-order (or rpm-frequency) maps over changing speed",
    .synopsis = "REC --tach CH [--orders-max K] [--resolution ORDERS] [--rpm-step RPM] [--frequency] "
                "[--json] [-o OUT]",
    .description = description, .options = options, .positionals = positionals, .epilog = epilog,
    .run = run_ordermap };
