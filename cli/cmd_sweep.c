/* `gearbench sweep`: parameter sweeps of the LP model (paper section 5.3, Table 9,
 * Figs. 28-29; README.md) over a grid of --vary values or a design sampled from --dist
 * distributions (--sample, --sobol: docs/uncertainty.md), in parallel, in shards for
 * a cluster's job array, and `--merge` to join the shards' folders into one. */
#include "cli.h"
#include "cli_dist.h"
#include "model_options.h"

#include "gearbench/insights.h"
#include "gearbench/output.h"
#include "gearbench/results.h"
#include "gearbench/validate.h"

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const char description[] =
    "Run the worm gear LP model over a grid of parameter values and report, per point,\n"
    "the force contributions (mean and sum of the first three mesh harmonics of the\n"
    "mesh, viscous and friction forces per body and direction, as `gearbench\n"
    "contributions`), the Index_TSA of each bearing force and of the TE, the mean\n"
    "bearing forces, the mean speed and the efficiency (mean output / input power).\n"
    "\n"
    "Grid: each --vary names any parameter of the file (in file units, applied like\n"
    "--set after the model options) and its values; several --vary make the full\n"
    "Cartesian grid. Points are numbered k = 0, 1, ... in row-major order: the LAST\n"
    "--vary varies fastest (nested loops in command-line order).\n"
    "Shards: --shard I/N (1 <= I <= N) runs only the points with (k mod N) + 1 = I, so\n"
    "a job array of N tasks (e.g. SLURM: --shard $SLURM_ARRAY_TASK_ID/N) covers the grid\n"
    "exactly once; `--merge` joins the shards' folders, checks they come from the same\n"
    "grid (base parameters, axes, values, analysis), that no point is twice and none is\n"
    "missing, and writes the same files the unsharded run writes, bit for bit.\n"
    "Points run in parallel (OpenMP); the results do not depend on --jobs.\n"
    "Cluster: under MPI (`mpirun -np N gearbench sweep ...` or srun; docs/mpi.md) the\n"
    "points are spread over the N ranks, --jobs threads each; rank 0 prints and writes,\n"
    "and the outputs are those of the serial run, byte for byte (with --shard too).\n"
    "\n"
    "Uncertainty (docs/uncertainty.md): --sample N with one --dist per uncertain parameter\n"
    "(KEY=normal:MEAN:SD or KEY=uniform:LO:HI, file units; a normal is truncated at 6 SD\n"
    "and must stay inside the key's physical range) runs N Latin hypercube points drawn\n"
    "from --seed (default 1; the same seed gives the same points on any machine) and\n"
    "reports the mean, sd and 5/50/95 % bands of each bearing force's Index_TSA, the TE's\n"
    "Index_TSA and the efficiency. --sobol runs Saltelli's design instead: N (d + 2)\n"
    "points for d parameters, bands over its A and B rows, and the first-order (Saltelli\n"
    "2010) and total (Jansen) Sobol' indices of each quantity with 95 % bootstrap\n"
    "intervals. Shards, --resume and --merge work as for grids; the bands and indices are\n"
    "written once the folder holds the whole design (after --merge).\n";

static const char epilog[] =
    "output: -o DIR receives DIR/sweep.json, DIR/sweep.csv and DIR/sweep.html (a page of\n"
    "plots: the paper's Figs. 28-29 for a friction sweep); --json also prints the\n"
    "sweep.json document on stdout.\n"
    "\n"
    "A progress bar goes to stderr on a terminal, then a summary line. A point that\n"
    "fails (e.g. the solver) is kept in the outputs with its error, and the exit code is\n"
    "then that of its error. Example (the paper's Table 9 friction sweep):\n"
    "  $ gearbench sweep --speed-rpm 1800 --vary friction.mu=0,0.02,0.05,0.07,0.1 -o mu\n"
    "  gearbench sweep: 5 of 5 points (shard 1/1, 2 threads) in 1.8 s -> mu/sweep.json,\n"
    "  mu/sweep.csv, mu/sweep.html\n"
    "  $ gearbench sweep --vary friction.mu=0,0.05 --vary operation.gear_torque_Nm=4,8,12 \\\n"
    "        --shard 2/3 -o part2      # ... parts 1 and 3 likewise, then:\n"
    "  $ gearbench sweep --merge part1 part2 part3 -o grid\n"
    "  $ gearbench sweep --sample 64 --sobol --dist friction.mu=uniform:0.03:0.07 \\\n"
    "        --dist operation.gear_torque_Nm=normal:8:0.5 --seed 7 -o uq\n"
    "\n"
    "exit codes: 0 ok, 64 bad option (e.g. --shard 0/2, a malformed --dist, SD <= 0, LO >= HI,\n"
    "a distribution leaving the key's range, --sample below 4), 65 a point failed or the parts\n"
    "do not merge, 66 parameter file or sweep folder missing, 73 cannot create DIR,\n"
    "74 I/O error, 75 another gearbench is writing DIR, 78 bad parameters (unknown key\n"
    "or bad value in --vary or --set)\n";

static int parse_shard(const char *s, size_t *shard, size_t *shards)
{
    const char *slash = strchr(s, '/');
    long i, n;
    if (slash == NULL || slash == s) {
        gb_error_set(GB_EINVAL, "--shard: '%s' is not I/N", s);
        return GB_EINVAL;
    }
    char first[32];
    size_t len = (size_t)(slash - s);
    if (len >= sizeof first)
        return gb_error_set(GB_EINVAL, "--shard: '%s' is not I/N", s);
    memcpy(first, s, len);
    first[len] = '\0';
    if (cli_parse_int("--shard", slash + 1, 1, 1000000, &n) != GB_OK ||
        cli_parse_int("--shard", first, 1, 1000000, &i) != GB_OK)
        return gb_error_set(GB_EINVAL, "--shard: '%s' is not I/N with 1 <= I <= N", s);
    if (i > n)
        return gb_error_set(GB_EINVAL, "--shard: '%s': shard %ld of %ld does not exist "
                            "(1 <= I <= N)", s, i, n);
    *shard = (size_t)i;
    *shards = (size_t)n;
    return GB_OK;
}

/* Lock DIR and create its temporary folder before any work (docs/robustness.md). */
static int begin_dir(const char *cmd, const char *dir, gb_output_dir **od)
{
    if ((*od = gb_output_dir_begin(dir)) == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    return 0;
}

/* The checkpoint, PARENT/.BASE.checkpoint.json beside DIR (malloc'd) or NULL. Beside it,
 * not in it: DIR holds the old set or the new one, whole (the output-folder protocol), so
 * a killed sweep must not have added a file to the old set; and not in the run's
 * temporary folder, which the next run removes as a leftover. It is removed once the
 * complete outputs are in place. */
static char *checkpoint_path(const char *dir)
{
    size_t n = strlen(dir);
    while (n > 1 && dir[n - 1] == '/')
        n--;
    size_t base = n;
    while (base > 0 && dir[base - 1] != '/')
        base--;
    size_t len = n + sizeof "/..checkpoint.json" + 2;
    char *p = malloc(len);
    if (p != NULL)
        snprintf(p, len, "%.*s.%.*s.checkpoint.json", (int)base, dir, (int)(n - base), dir + base);
    return p;
}

/* after every point: the points done so far, atomically (gb_json_write_file) */
static int write_checkpoint(const gb_sweep_result *done, void *user)
{
    return gb_sweep_write_json(done, (const char *)user) != GB_OK;
}

/* What --resume continues from: the checkpoint, else a finished sweep.json, else NULL
 * with *rc 0 (nothing to resume: every point runs); NULL with *rc an exit code when a
 * file is there but unreadable. */
static gb_sweep_result *resume_from(const char *cmd, const char *dir, const char *ckpt, int *rc)
{
    *rc = 0;
    gb_sweep_result *r = gb_sweep_result_read_file(ckpt);
    if (r == NULL && gb_error_code() == GB_ENOINPUT)
        r = gb_sweep_result_read(dir);
    if (r == NULL && gb_error_code() != GB_ENOINPUT)
        *rc = cli_fail(cmd, gb_error_code(), "--resume: %s", gb_error_message());
    return r;
}

static int finish(const char *cmd, const gb_sweep_result *r, gb_output_dir *od, const char *output,
                  int json, const char *what, int *written)
{
    int rc = gb_sweep_write(r, gb_output_dir_temp(od));
    if (rc == GB_OK)
        rc = gb_output_dir_commit(od);
    else
        gb_output_dir_abort(od);
    if (rc != GB_OK)
        return cli_fail(cmd, rc, NULL);
    if (written != NULL)
        *written = 1;
    fprintf(stderr, "gearbench %s: %s -> %s/sweep.json, %s/sweep.csv, %s/sweep.html\n", cmd,
            what, output, output, output);
    int out = 0;
    if (json)
        out = cli_print_json(cmd, gb_sweep_result_json(r));
    else
        out = cli_finish_stdout(cmd);
    int st = gb_sweep_result_status(r);
    if (st != GB_OK)
        return cli_fail(cmd, st, NULL);
    return out;
}

static int merge(const char *cmd, int argc, char **argv, const char *output, int json)
{
    size_t n = (size_t)argc;
    gb_sweep_result **parts = calloc(n, sizeof *parts);
    if (parts == NULL)
        return cli_fail(cmd, GB_ENOMEM, "out of memory");
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++)
        if ((parts[i] = gb_sweep_result_read(argv[i])) == NULL)
            rc = cli_fail(cmd, gb_error_code(), NULL);
    gb_sweep_result *m = NULL;
    if (rc == 0 && (m = gb_sweep_merge((const gb_sweep_result *const *)parts, n)) == NULL)
        rc = cli_fail(cmd, gb_error_code(), "--merge: %s", gb_error_message());
    for (size_t i = 0; i < n; i++)
        gb_sweep_result_destroy(parts[i]);
    free(parts);
    gb_output_dir *od = NULL;
    if (rc == 0 && (rc = begin_dir(cmd, output, &od)) == 0) {
        char what[96];
        snprintf(what, sizeof what, "%zu parts merged, %zu points", n,
                 gb_sweep_result_count(m));
        rc = finish(cmd, m, od, output, json, what, NULL);
    }
    gb_sweep_result_destroy(m);
    return rc;
}

/* The grid: the model options' parameters and one axis per --vary (exit code or 0). */
static int build_grid(const char *cmd, const cli_model_options *mo, const char **vary, size_t n_vary,
                      gb_sweep **out)
{
    gb_params p;
    int rc;
    *out = NULL;
    if ((rc = cli_model_params(cmd, mo, &p)) != 0)
        return rc;
    gb_sweep *grid = gb_sweep_create(&p);
    if (grid == NULL)
        return cli_fail(cmd, gb_error_code(), NULL);
    for (size_t i = 0; i < n_vary && rc == 0; i++) {
        int e = gb_sweep_add_axis(grid, vary[i]);
        if (e == GB_EINVAL)
            rc = cli_usage(cmd, "%s", gb_error_message());
        else if (e != GB_OK)
            rc = cli_fail(cmd, e, NULL);
    }
    *out = grid;
    return rc;
}

/* A sampled design: --sample N [--sobol] [--seed S] and one factor per --dist. */
static int build_design(const char *cmd, const cli_model_options *mo, size_t n, int sobol,
                        unsigned long long seed, const char **dist, size_t n_dist, gb_sweep **out)
{
    gb_params p;
    int rc;
    *out = NULL;
    if ((rc = cli_model_params(cmd, mo, &p)) != 0)
        return rc;
    gb_sweep *g = gb_sweep_create_sampled(&p, sobol ? GB_SWEEP_SALTELLI : GB_SWEEP_LHS, n,
                                          (uint64_t)seed);
    if (g == NULL)
        return gb_error_code() == GB_EINVAL ? cli_usage(cmd, "%s", gb_error_message())
                                            : cli_fail(cmd, gb_error_code(), NULL);
    for (size_t i = 0; i < n_dist && rc == 0; i++) {
        int e = gb_sweep_add_factor(g, dist[i]);
        if (e == GB_EINVAL)
            rc = cli_usage(cmd, "%s", gb_error_message());
        else if (e != GB_OK)
            rc = cli_fail(cmd, e, NULL);
    }
    *out = g;
    return rc;
}

/* What a sweep run was asked for, beside its grid. */
typedef struct sweep_job {
    const char *output;
    int json, resume;
    long jobs, spr;
    size_t shard, shards;
    const gb_distributor *dist;   /* the ranks (docs/mpi.md); rank 0 writes */
} sweep_job;

/* Run the grid's points (those of the checkpoint `prior` kept) with a checkpoint at ckpt
 * after every point, then publish the outputs into od (taken over). */
static int run_points(const char *cmd, const gb_sweep *grid, const sweep_job *job, gb_output_dir *od,
                      char *ckpt, const gb_sweep_result *prior)
{
    const char *output = job->output;
    const long jobs = job->jobs;
    const size_t shard = job->shard, shards = job->shards;
    int rc = 0;
    gb_sweep_options so;
    gb_sweep_options_init(&so);
    so.jobs = (int)jobs;
    so.shard = shard;
    so.shards = shards;
    so.analysis.samples_per_rev = (size_t)job->spr;
    so.resume = prior;
    so.distributor = job->dist;
    const int writer = job->dist->rank == 0;   /* the other ranks compute, and write nothing */
    so.checkpoint = writer ? write_checkpoint : NULL;
    so.checkpoint_user = ckpt;
    const char *stop = getenv("GEARBENCH_SWEEP_STOP_AFTER");   /* the tests' kill */
    if (stop != NULL && *stop != '\0')
        so.stop_after = (size_t)strtoul(stop, NULL, 10);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    gb_sweep_result *r = NULL;
    int e = gb_sweep_run(grid, &so, &r, writer ? cli_progress : NULL, (void *)cmd);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (!writer) {
        rc = 0;   /* an error is every rank's (agreed): rank 0 reports it with its exit code */
    } else if (e != GB_OK) {
        gb_output_dir_abort(od);
        rc = cli_fail(cmd, e, NULL);
    } else {
        if (prior != NULL)
            fprintf(stderr, "gearbench %s: resumed: %zu points from the checkpoint\n", cmd,
                    gb_sweep_result_count(prior));
        double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
        char what[160];
        int threads = jobs > 0 ? (int)jobs : omp_get_num_procs();
        char ranks[48] = "";
        if (job->dist->size > 1)
            snprintf(ranks, sizeof ranks, "%d ranks x ", job->dist->size);
        snprintf(what, sizeof what, "%zu of %zu points (shard %zu/%zu, %s%d thread%s) in %.1f s",
                 gb_sweep_result_count(r), gb_sweep_point_count(grid), shard, shards, ranks,
                 threads, threads == 1 ? "" : "s", secs);
        int written = 0;
        rc = finish(cmd, r, od, output, job->json, what, &written);
        /* the outputs are complete: the checkpoint has served */
        if (written)
            unlink(ckpt);
    }
    gb_sweep_result_destroy(r);
    return rc;
}

/* Lock the output folder, find what --resume continues from, run and publish. */
static int sweep_into(const char *cmd, const gb_sweep *grid, const sweep_job *job)
{
    const char *output = job->output;
    gb_output_dir *od = NULL;
    char *ckpt = NULL;
    gb_sweep_result *prior = NULL;
    int rc = 0;
    if (job->dist->rank == 0) {   /* the folder and the checkpoint are rank 0's */
        rc = begin_dir(cmd, output, &od);
        if (rc == 0 && (ckpt = checkpoint_path(output)) == NULL)
            rc = cli_fail(cmd, GB_ENOMEM, "out of memory");
        if (rc == 0 && job->resume && (prior = resume_from(cmd, output, ckpt, &rc)) == NULL && rc == 0)
            fprintf(stderr, "gearbench %s: --resume: no checkpoint or sweep.json in '%s': every "
                            "point runs\n", cmd, output);
    }
    /* the other ranks go on only when rank 0 can (else they would wait for it) */
    int go = rc == 0;
    if (job->dist->size > 1 && gb_distributor_agree(job->dist, go ? GB_OK : GB_ECANTCREAT) != GB_OK)
        go = 0;   /* rank 0 stopped and reports why; the others end with 0 */
    if (!go)
        gb_output_dir_abort(od);
    else
        rc = run_points(cmd, grid, job, od, ckpt, prior);
    gb_sweep_result_destroy(prior);
    free(ckpt);
    return rc;
}

typedef struct sweep_args {
    cli_model_options mo;
    cli_strings vary, dirs, dist;
    long jobs, spr;
    size_t shard, shards, sample;
    unsigned long long seed;
    int merge, resume, sobol, seed_given;
    cli_output out;
} sweep_args;

static int seed_option(void *base, const cli_option *o, const char *name, const char *arg)
{
    (void)o;
    sweep_args *a = base;
    char *end;
    errno = 0;
    unsigned long long v = strtoull(arg, &end, 10);
    if (arg[0] == '\0' || arg[0] == '-' || *end != '\0' || errno != 0 || v > (unsigned long long)INT64_MAX)
        return gb_error_set(GB_EINVAL, "%s: '%s' is not a seed (an integer in 0..%lld)", name, arg,
                            (long long)INT64_MAX);
    a->seed = v;
    a->seed_given = 1;
    return GB_OK;
}

static int shard_option(void *base, const cli_option *o, const char *name, const char *arg)
{
    sweep_args *a = base;
    return parse_shard(arg, &a->shard, &a->shards);
}

static const cli_option options[] = {
    CLI_KEYVAL("vary", sweep_args, vary, "SECTION.KEY=V1,V2,...", "a grid axis (repeatable, up to 8)"),
    CLI_SIZE("sample", 0, sweep_args, sample, 1, GB_SWEEP_MAX_POINTS, "N",
             "a sampled design instead of a grid: N Latin hypercube points (with --sobol: N base "
             "samples of Saltelli's design, N (d + 2) points); at least 4"),
    CLI_KEYVAL("dist", sweep_args, dist, "SECTION.KEY=normal:MEAN:SD|uniform:LO:HI",
               "an uncertain parameter of --sample (repeatable, file units; normals truncated at "
               "6 SD)"),
    CLI_FLAG("sobol", 0, sweep_args, sobol,
             "with --sample: Saltelli's design, first-order and total Sobol' indices"),
    CLI_CALLBACK("seed", 0, seed_option, 0, "S",
                 "the design's seed, 0..2^63-1 (default 1): the same seed, the same points"),
    CLI_INT("jobs", 'j', sweep_args, jobs, 1, 1024, 0, "N", "threads (default: one per core)"),
    CLI_CALLBACK("shard", 0, shard_option, 0, "I/N", "run shard I of N (default 1/1: every point)"),
    CLI_INT("samples-per-rev", 0, sweep_args, spr, 8, 1L << 20, CLI_EVEN, "S",
            "angle-domain samples per worm revolution (default 1024)"),
    CLI_FLAG("resume", 0, sweep_args, resume,
             "continue a sweep into DIR that was stopped: the points in its checkpoint "
             ".DIR.checkpoint.json beside DIR (written atomically after every point, removed when "
             "the sweep is done) or a finished DIR/sweep.json are kept, the others run; the result "
             "is the one an uninterrupted run gives, bit for bit. The settings must be the "
             "checkpoint's (exit 65 naming the first that differs); without either file every "
             "point runs"),
    CLI_FLAG("merge", 0, sweep_args, merge, "the arguments are sweep folders to join (no model options)"),
    CLI_GROUP(sweep_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_DIR),
    CLI_GROUP(sweep_args, mo, cli_model_table, "", 0),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("DIR", sweep_args, dirs, CLI_MANY | CLI_OPTIONAL, NULL, "with --merge: the sweep folders to join"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_sweep;

static int run(int argc, char **argv)
{
    const char *cmd = "sweep";
    sweep_args a = { .spr = 1024, .shard = 1, .shards = 1, .seed = 1 };
    cli_model_options_init(&a.mo);
    const gb_distributor *dist = NULL;
    int rc = cli_dist_begin(cmd, &dist);
    if (rc != 0)
        return rc;
    rc = cli_parse(&gb_cmd_sweep, argc, argv, &a);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        cli_strings_free(&a.vary);
        cli_strings_free(&a.dirs);
        cli_strings_free(&a.dist);
        return cli_dist_end(dist, rc < 0 ? 0 : rc);
    }
    cli_model_options mo = a.mo;
    const char *output = a.out.path;
    int json = a.out.json, do_merge = a.merge, resume = a.resume;
    long jobs = a.jobs, spr = a.spr;
    size_t shard = a.shard, shards = a.shards;
    const char **vary = a.vary.v;
    size_t n_vary = a.vary.n;
    if (rc == 0 && output == NULL)
        rc = cli_usage(cmd, "no output: give -o DIR");
    if (rc == 0 && do_merge) {
        if (mo.params != NULL || mo.sets.n > 0 || !isnan(mo.speed_rpm) || !isnan(mo.torque_nm) ||
            !isnan(mo.duration_s) || n_vary > 0 || shards != 1 || resume || a.sample > 0 ||
            a.dist.n > 0 || a.sobol || a.seed_given)
            rc = cli_usage(cmd, "--merge joins finished sweeps: it takes no model options, "
                           "--vary, --sample, --dist, --sobol, --seed, --shard or --resume");
        else if (a.dirs.n == 0)
            rc = cli_usage(cmd, "--merge: give the sweep folders to join");
        else if (dist->rank == 0)   /* no computing to share: rank 0 merges */
            rc = merge(cmd, (int)a.dirs.n, (char **)a.dirs.v, output, json);
        goto done;
    }
    if (rc == 0 && a.dirs.n > 0)
        rc = cli_usage(cmd, "unexpected argument '%s'", a.dirs.v[0]);
    if (rc == 0 && a.sample > 0 && n_vary > 0)
        rc = cli_usage(cmd, "--sample draws a design over --dist parameters; --vary makes a "
                       "grid: give one or the other");
    if (rc == 0 && a.sample > 0 && a.dist.n == 0)
        rc = cli_usage(cmd, "--sample %zu: nothing to sample: give --dist "
                       "SECTION.KEY=normal:MEAN:SD or SECTION.KEY=uniform:LO:HI", a.sample);
    if (rc == 0 && a.sample == 0 && (a.dist.n > 0 || a.sobol || a.seed_given))
        rc = cli_usage(cmd, "%s needs --sample N (the number of samples)",
                       a.dist.n > 0 ? "--dist" : a.sobol ? "--sobol" : "--seed");
    if (rc == 0 && n_vary == 0 && a.sample == 0)
        rc = cli_usage(cmd, "nothing to vary: give --vary SECTION.KEY=V1,V2,... or --sample N "
                       "--dist SECTION.KEY=normal:MEAN:SD");
    if (rc != 0)
        goto done;

    gb_sweep *grid = NULL;
    if (a.sample > 0)
        rc = build_design(cmd, &mo, a.sample, a.sobol, a.seed, a.dist.v, a.dist.n, &grid);
    else
        rc = build_grid(cmd, &mo, vary, n_vary, &grid);
    if (rc == 0) {
        const sweep_job job = { .output = output, .json = json, .resume = resume, .jobs = jobs,
                                .spr = spr, .shard = shard, .shards = shards, .dist = dist };
        rc = sweep_into(cmd, grid, &job);
    }
    gb_sweep_destroy(grid);
done:
    cli_model_options_free(&mo);
    free(vary);
    cli_strings_free(&a.dirs);
    cli_strings_free(&a.dist);
    return cli_dist_end(dist, rc);
}

const gb_command gb_cmd_sweep = {
    .name = "sweep", .summary = "parameter sweeps of the LP model (shardable, mergeable)",
    .synopsis = "[model options] --vary SECTION.KEY=V1,V2,... [--vary ...] [--jobs N]\n"
                "[--shard I/N] [--samples-per-rev S] [--json] [--resume] -o DIR\n"
                "[model options] --sample N [--sobol] --dist SECTION.KEY=normal:MEAN:SD|"
                "uniform:LO:HI [--dist ...]\n[--seed S] [--jobs N] [--shard I/N] [--json] "
                "[--resume] -o DIR\n"
                "--merge DIR1 DIR2 ... [--json] -o DIR",
    .description = description, .options = options, .positionals = positionals,
    .epilog = epilog, .run = run};
