/* bench_chain: the measurement chain's throughput against the targets — a
 * 60 s, 8-channel, 25.6 kHz recording (tach_worm 25 ppr, tach_gear 215 ppr, six
 * accelerometers of known worm orders + a 50 Hz line + noise) is synthesised into
 * an HDF5 file, then read and processed (edges, IAS, angle domain, TSA, orders) on
 * one core: seconds per stage, total, samples/s and peak RSS, and the same chain in
 * numpy/scipy (bench/chain_numpy.py, cubic splines) for the speed ratio. The main
 * figure is gb_chain_run_file (the chain straight from the file, reading only the
 * channels it uses, the non-tach ones a chunk at a time), checked to give the bits of
 * gb_recording_read + gb_chain_run, which is timed beside it; the peak RSS of each,
 * run once in a fresh child, shows what the streaming saves. Also timed:
 * the C chain doing only what the numpy one does (linear edges, no anti-alias filter),
 * and numpy doing what the C one does in the angle domain (the same anti-alias FIR in
 * front of its splines, on the deflated file), for like-for-like ratios both ways, and
 * the first run of the process (cold pages) beside the best of --repeat runs (default
 * 3; the machine is shared).
 * The two-core figure: gb_chain_run_file with jobs = 2 on two of the cores the process
 * was given, the same bits checked, against the one-core numpy chain (target 35x).
 * Both files: the writer's default (shuffle + deflate) and the same recording
 * uncompressed, where the read is a copy and the ratio is the chain's.
 * --trace: only the two-core run, step by step on its calling thread (with --keep DIR,
 * the files an earlier run kept there are used as they are).
 * usage: bench_chain [--seconds S] [--samples-per-rev N] [--float64] [--keep DIR]
 *                    [--repeat N] [--no-python] [--trace] */
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#include <math.h>
#include <sched.h>
#include <sndfile.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include "bench_clock.h"
#include "../src/common/trace.h"

#define FS 25600.0
#define RPM 1200.0
#define TARGET_TOTAL_S 1.0
#define TARGET_RATIO 20.0
#define TARGET_RATIO_2CORES 35.0

static const char *const ACC[6] = { "acc_worm_x", "acc_worm_y", "acc_worm_z",
                                    "acc_gear_x", "acc_gear_y", "acc_gear_z" };


/* CPU seconds of this process: on a shared machine the wall clock also counts the
 * time others hold the core */
static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* worm angle under a 2 % speed fluctuation at 1.3 Hz */
static double theta_worm(double t)
{
    const double f0 = RPM / 60.0, eps = 0.02, ff = 1.3;
    return 2.0 * M_PI * f0 * (t + eps / (2.0 * M_PI * ff) * sin(2.0 * M_PI * ff * t));
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double rng_normal(void)
{
    double u[2];
    for (int i = 0; i < 2; i++) {
        rng_state ^= rng_state << 13;
        rng_state ^= rng_state >> 7;
        rng_state ^= rng_state << 17;
        u[i] = ((double)(rng_state >> 11) + 0.5) / 9007199254740992.0;
    }
    return sqrt(-2.0 * log(u[0])) * cos(2.0 * M_PI * u[1]);
}

/* mesh order 1 of amplitude (c + 1) / 2, its harmonics, and a gear order */
static double amp1(int c)
{
    return 0.5 * (double)(c + 1);
}

/* The recording as a float WAV (8 interleaved channels, the values as they are) with
 * its NAME.wav.channels sidecar (name unit scale ppr), the usual DAQ export. 0 on success. */
static int write_wav(const gb_recording *rec, const char *path)
{
    const size_t nch = gb_recording_count(rec);
    gb_channel ch[8];
    if (nch == 0 || nch > 8)
        return 1;
    for (size_t c = 0; c < nch; c++)
        if (gb_recording_channel(rec, c, &ch[c]) != GB_OK || ch[c].length != ch[0].length)
            return 1;
    char side[4300];
    snprintf(side, sizeof side, "%s.channels", path);
    FILE *fp = fopen(side, "w");
    if (fp == NULL)
        return 1;
    for (size_t c = 0; c < nch; c++)
        fprintf(fp, "%s %s 1 %d\n", ch[c].name, ch[c].unit[0] ? ch[c].unit : "-", ch[c].ppr);
    if (fclose(fp) != 0)
        return 1;
    SF_INFO info = { 0 };
    info.samplerate = (int)ch[0].sample_rate;
    info.channels = (int)nch;
    info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
    SNDFILE *sf = sf_open(path, SFM_WRITE, &info);
    if (sf == NULL)
        return 1;
    enum { FRAMES = 4096 };
    float buf[FRAMES * 8];
    int ok = 1;
    for (size_t i0 = 0; ok && i0 < ch[0].length; i0 += FRAMES) {
        size_t nf = ch[0].length - i0 < FRAMES ? ch[0].length - i0 : FRAMES;
        for (size_t i = 0; i < nf; i++)
            for (size_t c = 0; c < nch; c++)
                buf[i * nch + c] = (float)ch[c].data[i0 + i];
        ok = sf_writef_float(sf, buf, (sf_count_t)nf) == (sf_count_t)nf;
    }
    return sf_close(sf) == 0 && ok ? 0 : 1;
}

static int synthesise(const char *path, const char *raw_path, const char *wav_path, double seconds,
                      int float32)
{
    const size_t n = (size_t)(seconds * FS);
    const double theta_rate = 5000.0;
    const size_t nth = (size_t)(seconds * theta_rate) + 16;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    gb_recording *rec = gb_recording_create();
    if (th == NULL || x == NULL || rec == NULL) {
        fprintf(stderr, "bench_chain: out of memory\n");
        return 1;
    }
    for (size_t k = 0; k < nth; k++)
        th[k] = theta_worm((double)k / theta_rate);
    gb_pulse_synth_options so;
    gb_pulse_synth_options_init(&so, 25);
    if (gb_pulse_synthesize(th, nth, theta_rate, x, n, FS, &so, NULL, NULL) != GB_OK ||
        gb_recording_add(rec, "tach_worm", "V", FS, x, n) != GB_OK ||
        gb_recording_set_ppr(rec, 0, 25) != GB_OK)
        goto fail;
    for (size_t k = 0; k < nth; k++)
        th[k] /= 30.0;
    gb_pulse_synth_options_init(&so, 215);
    if (gb_pulse_synthesize(th, nth, theta_rate, x, n, FS, &so, NULL, NULL) != GB_OK ||
        gb_recording_add(rec, "tach_gear", "V", FS, x, n) != GB_OK ||
        gb_recording_set_ppr(rec, 1, 215) != GB_OK)
        goto fail;
    for (int c = 0; c < 6; c++) {
        for (size_t i = 0; i < n; i++) {
            double t = (double)i / FS, w = theta_worm(t);
            x[i] = amp1(c) * cos(w + 0.3 * c) + 0.3 * cos(2.0 * w - 1.0) + 0.2 * cos(3.0 * w + 0.5) +
                   0.1 * cos(60.0 * w) + 0.2 * cos(w / 30.0 * 2.0) +
                   0.3 * cos(2.0 * M_PI * 50.0 * t) + 0.5 * rng_normal();
        }
        if (gb_recording_add(rec, ACC[c], "m/s2", FS, x, n) != GB_OK)
            goto fail;
    }
    gb_recording_set_meta_number(rec, "speed_rpm", RPM);
    gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = float32, .deflate_level = -1 }, raw = { .format = GB_FORMAT_HDF5, .float32 = float32 };
    if (gb_recording_write(rec, path, &wo) != GB_OK || gb_recording_write(rec, raw_path, &raw) != GB_OK)
        goto fail;
    if (float32 && write_wav(rec, wav_path) != 0) {
        fprintf(stderr, "bench_chain: cannot write '%s'\n", wav_path);
        return 1;
    }
    gb_recording_destroy(rec);
    free(th);
    free(x);
    return 0;
fail:
    fprintf(stderr, "bench_chain: synthesis failed: %s\n", gb_error_message());
    return 1;
}

static double peak_rss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

/* threads of the chain: one for every figure but the two-core one */
static int chain_jobs = 1;

/* The chain's options, the same for every path timed here */
static void chain_options(gb_chain_options *opt, size_t S)
{
    gb_chain_options_init(opt);
    opt->tach = "tach_worm";
    opt->samples_per_rev = S;
    opt->jobs = chain_jobs;
}

/* The chain stage by stage through the public API, as gb_chain_run did it before its
 * anti-alias filter moved to the order domain (a time-domain FIR at 0.45 S orders of the
 * lowest speed, then S per revolution directly; kept as the stage breakdown: the stages
 * are the same, the fine grid costs gb_chain_run 25 % more interpolation here) (the TSA
 * summed while resampling), for the per-stage CPU times st[6]: tach (edges, pulse
 * check, theta spline), IAS + cut-off, angle grid, resampler plan, resampling + TSA
 * of the six channels, orders. plain = 1: only what chain_numpy.py does (linear edge
 * crossings, no anti-alias filter). index[6] = order 1 of each channel. */
static int staged(const gb_recording *rec, size_t S, int plain, double *st, double *index)
{
    gb_channel tch;
    if (gb_recording_get(rec, "tach_worm", &tch) != GB_OK)
        return 1;
    gb_tach_options topt;
    gb_tach_options_init(&topt, 25);
    if (plain)
        topt.edges.method = GB_EDGE_LINEAR;
    double t0 = cpu_s();
    gb_tach *tach = gb_tach_from_pulses(tch.data, tch.length, tch.sample_rate, &topt);
    if (tach == NULL)
        return 1;
    double t1 = cpu_s();
    double *tm = NULL, *rpm = NULL;
    size_t ni = 0;
    if (gb_tach_ias(tach, &tm, &rpm, &ni) != GB_OK)
        return 1;
    double mn = INFINITY;
    for (size_t i = 0; i < ni; i++)
        mn = fmin(mn, rpm[i]);
    double cutoff = plain ? 0.0 : gb_resampler_cutoff(S, mn / 60.0);
    double t2 = cpu_s();
    double th0, *tq = NULL;
    size_t revs = 0;
    if (gb_tach_angle_grid(tach, S, gb_resampler_margin(FS, cutoff), &th0, &revs, &tq) != GB_OK)
        return 1;
    double t3 = cpu_s();
    gb_resampler *rs = gb_resampler_create(FS, tch.length, tq, revs * S, cutoff);
    double t4 = cpu_s();
    double *tsa = malloc(S * sizeof *tsa), *amp = malloc(S / 2 * sizeof *amp);
    gb_orders *o = gb_orders_create(S);
    if (rs == NULL || tsa == NULL || amp == NULL || o == NULL)
        return 1;
    /* the six channels resampled together, as gb_chain_run does */
    const double *xs[6];
    double *tsas[6];
    for (int c = 0; c < 6; c++) {
        gb_channel ch;
        gb_recording_get(rec, ACC[c], &ch);
        xs[c] = ch.data;
        tsas[c] = malloc(S * sizeof *tsas[c]);
        if (tsas[c] == NULL)
            return 1;
    }
    double a = cpu_s();
    if (gb_resampler_execute_tsa_many(rs, xs, 6, S, tsas, NULL) != GB_OK)
        return 1;
    double b = cpu_s();
    for (int c = 0; c < 6; c++) {
        if (gb_orders_execute(o, tsas[c], amp, NULL) != GB_OK)
            return 1;
        index[c] = amp[1];
        free(tsas[c]);
    }
    double rs_t = b - a, ord_t = cpu_s() - b;
    st[0] = t1 - t0;
    st[1] = t2 - t1;
    st[2] = t3 - t2;
    st[3] = t4 - t3;
    st[4] = rs_t;
    st[5] = ord_t;
    gb_orders_destroy(o);
    gb_resampler_destroy(rs);
    gb_tach_destroy(tach);
    free(tm);
    free(rpm);
    free(tq);
    free(tsa);
    free(amp);
    return 0;
}

/* Peak RSS in MB of a fresh child that runs, once on `path`, nothing (what it
 * inherits: the parent's pages at fork count in the child's ru_maxrss, so call this
 * while the parent is small), gb_chain_run_file (what = 1) or gb_recording_read +
 * gb_chain_run (what = 2); NAN when the child fails. wait4 gives this child's usage
 * alone: RUSAGE_CHILDREN would be the maximum over all children, the synthesis too. */
static double child_peak_rss_mb(const char *path, size_t S, int what)
{
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
        gb_chain_options opt;
        chain_options(&opt, S);
        gb_chain_result *res = NULL;
        if (what == 1) {
            res = gb_chain_run_file(path, NULL, &opt);
        } else if (what == 2) {
            gb_recording *rec = gb_recording_read(path, NULL);
            res = rec != NULL ? gb_chain_run(rec, &opt) : NULL;
            gb_recording_destroy(rec);
        }
        int bad = what != 0 && res == NULL;
        if (bad)
            fprintf(stderr, "bench_chain: child: %s\n", gb_error_message());
        gb_chain_result_destroy(res);
        _exit(bad);
    }
    int status = 0;
    struct rusage ru;
    if (pid < 0 || wait4(pid, &status, 0, &ru) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return NAN;
    return (double)ru.ru_maxrss / 1024.0;
}

/* Runs python (antialias: with the C chain's anti-alias FIR in front of its splines);
 * returns its "total", "chain" and "read" seconds (wall, CPU), or NAN. */
static void run_python(const char *h5, size_t S, int repeat, int antialias, double *total,
                       double *chain, double *ctotal, double *cchain, double *read)
{
    *total = *chain = *ctotal = *cchain = *read = NAN;
    if (system("/usr/bin/python3 -c 'import numpy, scipy, h5py' >/dev/null 2>&1") != 0) {
        printf("python: /usr/bin/python3 with numpy, scipy and h5py not found; ratio skipped\n");
        return;
    }
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s/bench/chain_numpy.py' '%s' %zu tach_worm %d%s",
             GB_SOURCE_DIR, h5, S, repeat, antialias ? " antialias" : "");
    FILE *p = popen(cmd, "r");
    if (p == NULL)
        return;
    char line[1024];
    while (fgets(line, sizeof line, p) != NULL) {
        fputs("  numpy| ", stdout);
        fputs(line, stdout);
        sscanf(line, "total_s %lf", total);
        sscanf(line, "chain_s %lf", chain);
        sscanf(line, "total_cpu_s %lf", ctotal);
        sscanf(line, "chain_cpu_s %lf", cchain);
        sscanf(line, "read_s %lf", read);
    }
    pclose(p);
}

/* Best-of-`repeat` wall and CPU seconds of gb_recording_read + gb_chain_run on `path`,
 * and the CPU time of the first run (cold pages); the last run's recording and result
 * are handed back (the caller destroys them). 0 on success. */
typedef struct c_timing {
    double t_read, t_chain, c_read, c_chain, first_read, first_chain;
} c_timing;

static int c_chain_timed(const char *path, size_t S, int repeat, c_timing *ct, gb_recording **rec_out,
                         gb_chain_result **res_out)
{
    ct->t_read = ct->t_chain = ct->c_read = ct->c_chain = INFINITY;
    gb_recording *rec = NULL;
    gb_chain_result *res = NULL;
    for (int r = 0; r < repeat; r++) {
        gb_chain_result_destroy(res);
        gb_recording_destroy(rec);
        double t0 = now(), u0 = cpu_s();
        rec = gb_recording_read(path, NULL);
        if (rec == NULL) {
            fprintf(stderr, "bench_chain: %s\n", gb_error_message());
            return 1;
        }
        double t1 = now(), u1 = cpu_s();
        gb_chain_options opt;
        chain_options(&opt, S);
        res = gb_chain_run(rec, &opt);
        if (res == NULL) {
            fprintf(stderr, "bench_chain: %s\n", gb_error_message());
            gb_recording_destroy(rec);
            return 1;
        }
        double t2 = now(), u2 = cpu_s();
        if (r == 0) {
            ct->first_read = u1 - u0;
            ct->first_chain = u2 - u1;
        }
        ct->t_read = fmin(ct->t_read, t1 - t0);
        ct->t_chain = fmin(ct->t_chain, t2 - t1);
        ct->c_read = fmin(ct->c_read, u1 - u0);
        ct->c_chain = fmin(ct->c_chain, u2 - u1);
    }
    *rec_out = rec;
    *res_out = res;
    return 0;
}

/* 0 when `b` is `a` to the bit: the same channels and revolutions, the TSA, orders and
 * index of each channel byte for byte (memcmp, so that not even a -0.0 or a NaN
 * payload differs); else says what differs on stderr. */
static int same_result(const gb_chain_result *a, const gb_chain_result *b, const char *path)
{
    if (a->n_channels != b->n_channels || a->revolutions != b->revolutions ||
        a->samples_per_rev != b->samples_per_rev) {
        fprintf(stderr, "bench_chain: %s: gb_chain_run_file gives %zu channels x %zu revolutions x S %zu, "
                        "read + chain %zu x %zu x %zu\n", path, b->n_channels, b->revolutions,
                b->samples_per_rev, a->n_channels, a->revolutions, a->samples_per_rev);
        return 1;
    }
    const size_t S = a->samples_per_rev;
    for (size_t c = 0; c < a->n_channels; c++) {
        const gb_chain_channel *x = &a->channels[c], *y = &b->channels[c];
        const char *what = strcmp(x->name, y->name) != 0                      ? "name"
                           : memcmp(x->tsa, y->tsa, S * sizeof *x->tsa) != 0 ? "TSA"
                           : memcmp(x->orders, y->orders, S / 2 * sizeof *x->orders) != 0 ? "orders"
                           : memcmp(&x->index, &y->index, sizeof x->index) != 0 ? "index"
                                                                                 : NULL;
        if (what != NULL) {
            fprintf(stderr, "bench_chain: %s: channel %zu (%s / %s): gb_chain_run_file's %s differs from "
                            "read + chain's (index %.17g / %.17g)\n", path, c, x->name, y->name, what,
                    x->index, y->index);
            return 1;
        }
    }
    return 0;
}

/* Best-of-`repeat` wall and CPU seconds of gb_chain_run_file on `path`, each run's
 * result checked against `ref` (gb_recording_read + gb_chain_run on the same file).
 * 0 on success, 1 on an error, 2 when a result differs. */
static int c_file_timed(const char *path, size_t S, int repeat, const gb_chain_result *ref, double *t,
                        double *c)
{
    *t = *c = INFINITY;
    gb_chain_options opt;
    chain_options(&opt, S);
    for (int r = 0; r < repeat; r++) {
        double t0 = now(), u0 = cpu_s();
        gb_chain_result *res = gb_chain_run_file(path, NULL, &opt);
        double t1 = now(), u1 = cpu_s();
        if (res == NULL) {
            fprintf(stderr, "bench_chain: %s\n", gb_error_message());
            return 1;
        }
        int differs = same_result(ref, res, path);
        gb_chain_result_destroy(res);
        if (differs)
            return 2;
        *t = fmin(*t, t1 - t0);
        *c = fmin(*c, u1 - u0);
    }
    return 0;
}

/* ---- --trace: the two-core run's steps on its calling thread (its critical path) ----
 * gb_chain_run_file with jobs 2 on two cores, `repeat` times, each run's steps as the
 * library marks them on the calling thread (common/trace.h): per step the best wall and
 * calling-thread CPU time over the runs, and the results' checksum (FNV-1a of every
 * TSA, order spectrum and index), so that two builds can be compared bit for bit. */
enum { TRACE_MAX = 32 };

typedef struct trace_run {
    int n;
    const char *step[TRACE_MAX];
    double wall[TRACE_MAX], cpu[TRACE_MAX], proc[TRACE_MAX];   /* at each mark */
} trace_run;

static double thread_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void trace_hook(void *ctx, const char *step)
{
    trace_run *tr = ctx;
    if (tr->n < TRACE_MAX) {
        tr->step[tr->n] = step;
        tr->wall[tr->n] = now();
        tr->cpu[tr->n] = thread_cpu_s();
        tr->proc[tr->n] = cpu_s();
        tr->n++;
    }
}

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * 0x100000001b3ull;
    return h;
}

static uint64_t result_hash(const gb_chain_result *res)
{
    uint64_t h = 0xcbf29ce484222325ull;
    const size_t S = res->samples_per_rev;
    for (size_t c = 0; c < res->n_channels; c++) {
        const gb_chain_channel *x = &res->channels[c];
        h = fnv(h, x->tsa, S * sizeof *x->tsa);
        h = fnv(h, x->orders, S / 2 * sizeof *x->orders);
        h = fnv(h, &x->index, sizeof x->index);
    }
    return h;
}

static int trace_two_cores(const char *path, size_t S, int repeat, int jobs)
{
    gb_chain_options opt;
    chain_options(&opt, S);
    opt.jobs = 1;
    gb_chain_result *ref = gb_chain_run_file(path, NULL, &opt);
    if (ref == NULL) {
        fprintf(stderr, "bench_chain: %s\n", gb_error_message());
        return 65;
    }
    opt.jobs = jobs;
    trace_run best = { 0 };
    double best_wall = INFINITY, best_cpu = INFINITY, best_proc = INFINITY;
    int rc = 0;
    for (int r = 0; r < repeat && rc == 0; r++) {
        trace_run tr = { 0 };
        gb_trace_set(trace_hook, &tr);
        double p0 = cpu_s();
        trace_hook(&tr, "start");
        gb_chain_result *res = gb_chain_run_file(path, NULL, &opt);
        trace_hook(&tr, "end");
        double p1 = cpu_s();
        gb_trace_set(NULL, NULL);
        if (res == NULL) {
            fprintf(stderr, "bench_chain: %s\n", gb_error_message());
            rc = 65;
            break;
        }
        if (same_result(ref, res, path))
            rc = 2;
        gb_chain_result_destroy(res);
        const int e = tr.n - 1;
        best_wall = fmin(best_wall, tr.wall[e] - tr.wall[0]);
        best_cpu = fmin(best_cpu, tr.cpu[e] - tr.cpu[0]);
        best_proc = fmin(best_proc, p1 - p0);
        if (r == 0) {
            best = tr;
            for (int k = tr.n - 1; k > 0; k--) {
                best.wall[k] -= tr.wall[k - 1];
                best.cpu[k] -= tr.cpu[k - 1];
                best.proc[k] -= tr.proc[k - 1];
            }
        } else {
            for (int k = 1; k < tr.n && k < best.n; k++) {
                best.wall[k] = fmin(best.wall[k], tr.wall[k] - tr.wall[k - 1]);
                best.cpu[k] = fmin(best.cpu[k], tr.cpu[k] - tr.cpu[k - 1]);
                best.proc[k] = fmin(best.proc[k], tr.proc[k] - tr.proc[k - 1]);
            }
        }
    }
    if (rc == 0) {
        printf("gb_chain_run_file, jobs %d, best of %d (ms; each step's best alone; CPU of the calling\n"
               "thread and of the process, all threads), checksum %016llx:\n",
               jobs, repeat, (unsigned long long)result_hash(ref));
        printf("  %-16s %8s %8s %8s\n", "step", "wall", "thread", "process");
        for (int k = 1; k < best.n; k++)
            printf("  %-16s %8.2f %8.2f %8.2f\n", best.step[k], 1e3 * best.wall[k], 1e3 * best.cpu[k],
                   1e3 * best.proc[k]);
        printf("  %-16s %8.2f %8.2f  (process CPU %.2f)\n", "whole", 1e3 * best_wall, 1e3 * best_cpu,
               1e3 * best_proc);
    } else if (rc == 2) {
        fprintf(stderr, "bench_chain: --trace: a two-core result differs from one thread's\n");
    }
    gb_chain_result_destroy(ref);
    return rc;
}

/* Best-of-`repeat` wall seconds of gb_recording_read of only the channels the chain
 * uses (the tach and the six accelerometers), what h5py reads in chain_numpy.py;
 * NAN on an error. */
static double c_read_used_timed(const char *path, int repeat)
{
    const char *const used[7] = { "tach_worm", ACC[0], ACC[1], ACC[2], ACC[3], ACC[4], ACC[5] };
    gb_read_options ro = { .format = GB_FORMAT_AUTO, .channels = used, .n_channels = 7 };
    double best = INFINITY;
    for (int r = 0; r < repeat; r++) {
        double t0 = now();
        gb_recording *rec = gb_recording_read(path, &ro);
        double t1 = now();
        if (rec == NULL) {
            fprintf(stderr, "bench_chain: %s\n", gb_error_message());
            return NAN;
        }
        gb_recording_destroy(rec);
        best = fmin(best, t1 - t0);
    }
    return best;
}

int main(int argc, char **argv)
{
    double seconds = 60.0;
    size_t S = 1024;
    int float32 = 1, python = 1, repeat = 3;
    const char *keep = NULL;
    int trace = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--seconds") == 0 && i + 1 < argc)
            seconds = atof(argv[++i]);
        else if (strcmp(argv[i], "--samples-per-rev") == 0 && i + 1 < argc)
            S = (size_t)atol(argv[++i]);
        else if (strcmp(argv[i], "--float64") == 0)
            float32 = 0;
        else if (strcmp(argv[i], "--keep") == 0 && i + 1 < argc)
            keep = argv[++i];
        else if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
            repeat = atoi(argv[++i]);
        else if (strcmp(argv[i], "--no-python") == 0)
            python = 0;
        else if (strcmp(argv[i], "--trace") == 0)
            trace = 1;
        else {
            fprintf(stderr, "usage: bench_chain [--seconds S] [--samples-per-rev N] [--float64] "
                            "[--keep DIR] [--repeat N] [--no-python] [--trace]\n");
            return 64;
        }
    }
    if (!(seconds >= 2.0) || S < 4 || S % 2 || repeat < 1) {
        fprintf(stderr, "bench_chain: need --seconds >= 2, an even --samples-per-rev >= 4, --repeat >= 1\n");
        return 64;
    }
    /* one core, for this process and the python it runs; two of the cores it was given
     * for the two-core figure */
    cpu_set_t given, two;
    CPU_ZERO(&two);
    int ncpu2 = 0;
    if (sched_getaffinity(0, sizeof given, &given) == 0)
        for (int k = 0; k < CPU_SETSIZE && ncpu2 < 2; k++)
            if (CPU_ISSET(k, &given)) {
                CPU_SET(k, &two);
                ncpu2++;
            }
    cpu_set_t set;
    CPU_ZERO(&set);
    int cpu = sched_getcpu();
    CPU_SET(cpu >= 0 ? cpu : 0, &set);
    sched_setaffinity(0, sizeof set, &set);
    setenv("OMP_NUM_THREADS", "1", 1);
    setenv("OPENBLAS_NUM_THREADS", "1", 1);

    char dir[4096], h5[4200], h5raw[4200], wav[4200], wavside[4300];
    if (keep != NULL) {
        snprintf(dir, sizeof dir, "%s", keep);
    } else {
        const char *tmp = getenv("TMPDIR");
        snprintf(dir, sizeof dir, "%s/bench_chain.XXXXXX", tmp && tmp[0] ? tmp : "/tmp");
        if (mkdtemp(dir) == NULL) {
            perror("bench_chain: mkdtemp");
            return 73;
        }
    }
    snprintf(h5, sizeof h5, "%s/bench_%gs.h5", dir, seconds);
    snprintf(h5raw, sizeof h5raw, "%s/bench_%gs_raw.h5", dir, seconds);
    snprintf(wav, sizeof wav, "%s/bench_%gs.wav", dir, seconds);
    snprintf(wavside, sizeof wavside, "%s.channels", wav);
    const size_t n = (size_t)(seconds * FS);
    printf("bench_chain: %g s, 8 channels at %g Hz (%zu samples each, %s in HDF5), S = %zu, cpu %d\n",
           seconds, FS, n, float32 ? "float32" : "float64", S, cpu);
    /* --trace with --keep: the files kept by an earlier run are used as they are */
    if (trace && keep != NULL && access(h5, R_OK) == 0) {
        printf("bench_chain --trace: %s as it is (kept)\n", h5);
        if (ncpu2 != 2 || sched_setaffinity(0, sizeof two, &two) != 0) {
            fprintf(stderr, "bench_chain --trace: needs two cores\n");
            return 70;
        }
        return trace_two_cores(h5, S, repeat, 2);
    }
    /* synthesise in a child so that its memory does not count in our peak RSS */
    double ts = now();
    pid_t pid = fork();
    if (pid == 0)
        _exit(synthesise(h5, h5raw, wav, seconds, float32));
    int status = 0;
    if (pid < 0 || waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "bench_chain: synthesis failed\n");
        return 70;
    }
    printf("synthesis + write: %.2f s (not timed below) -> %s (shuffle + deflate 4, the writer's\n"
           "  default), %s (no compression) and %s (float WAV + .channels sidecar)\n", now() - ts, h5,
           h5raw, wav);
    if (trace) {
        if (ncpu2 != 2 || sched_setaffinity(0, sizeof two, &two) != 0) {
            fprintf(stderr, "bench_chain --trace: needs two cores\n");
            return 70;
        }
        return trace_two_cores(h5, S, repeat, 2);
    }

    /* 0. the peak RSS of each path alone, in fresh children forked now, while this
     * process holds next to nothing (a child counts the pages it inherits) */
    const double rss_idle = child_peak_rss_mb(h5, S, 0), rss_file = child_peak_rss_mb(h5, S, 1),
                 rss_mem = child_peak_rss_mb(h5, S, 2);
    if (!isfinite(rss_idle) || !isfinite(rss_file) || !isfinite(rss_mem)) {
        fprintf(stderr, "bench_chain: a peak-RSS child failed\n");
        return 65;
    }

    /* 1. read + gb_chain_run, the user's path until gb_chain_run_file: best of
     * `repeat`, wall and CPU time; then gb_chain_run_file, the main figure, checked
     * against it to the bit */
    c_timing ct;
    gb_recording *rec = NULL;
    gb_chain_result *res = NULL;
    if (c_chain_timed(h5, S, repeat, &ct, &rec, &res) != 0)
        return 65;
    double t_read = ct.t_read, t_chain = ct.t_chain, c_read = ct.c_read, c_chain = ct.c_chain;
    /* before gb_chain_run_file runs here, so that this stays the read + chain's peak */
    double rss = peak_rss_mb();
    double t_file, c_file;
    int rc = c_file_timed(h5, S, repeat, res, &t_file, &c_file);
    if (rc != 0)
        return rc == 2 ? 70 : 65;
    /* the same on two cores (gb_chain_options.jobs = 2), checked to the bit against the
     * one-thread read + chain */
    double t_file2 = NAN, c_file2 = NAN;
    if (ncpu2 == 2 && sched_setaffinity(0, sizeof two, &two) == 0) {
        chain_jobs = 2;
        rc = c_file_timed(h5, S, repeat, res, &t_file2, &c_file2);
        chain_jobs = 1;
        sched_setaffinity(0, sizeof set, &set);
        if (rc != 0)
            return rc == 2 ? 70 : 65;
    }
    printf("C chain on the deflated file (one core, best of %d; wall clock, CPU time):\n", repeat);
    printf("  gb_chain_run_file    %8.4f s  %8.4f s  target < %.1f s: %s (TSA, orders, index: the\n"
           "                       bits of read + chain below, checked)\n", t_file, c_file, TARGET_TOTAL_S,
           t_file < TARGET_TOTAL_S ? "met" : "NOT met");
    printf("  throughput           %8.1f Msamples/s (8 x %zu samples; tach_gear not read)\n",
           8.0 * (double)n / t_file / 1e6, n);
    if (isfinite(t_file2))
        printf("  two cores (jobs 2)   %8.4f s  %8.4f s  (%.2fx the one-core wall time; the same bits)\n",
               t_file2, c_file2, t_file / t_file2);
    else
        printf("  two cores (jobs 2)   skipped: this process was given one core\n");
    printf("  from memory: gb_recording_read (all 8 channels) + gb_chain_run:\n");
    printf("  read HDF5            %8.4f s  %8.4f s\n", t_read, c_read);
    printf("  gb_chain_run         %8.4f s  %8.4f s  (%zu revolutions, %.1f rpm, %zu channels)\n",
           t_chain, c_chain, res->revolutions, res->mean_rpm, res->n_channels);
    double total = t_read + t_chain, ctotal = c_read + c_chain;
    printf("  total read + chain   %8.4f s  %8.4f s  target < %.1f s: %s\n", total, ctotal,
           TARGET_TOTAL_S, total < TARGET_TOTAL_S ? "met" : "NOT met");
    printf("  peak RSS             %8.1f MB this process, read + chain (the recording alone: %.1f MB)\n", rss,
           8.0 * (double)n * sizeof(double) / 1048576.0);
    printf("  peak RSS, one run in a fresh child: gb_chain_run_file %.1f MB, read + chain %.1f MB\n"
           "                       (a child that runs nothing: %.1f MB; the tach alone: %.1f MB)\n",
           rss_file, rss_mem, rss_idle, (double)n * sizeof(double) / 1048576.0);
    printf("  first read + chain (fresh process, cold pages), CPU: read %.4f s, chain %.4f s\n",
           ct.first_read, ct.first_chain);

    /* 2. stage by stage (the same work through the public functions), then the C chain
     * reduced to what the numpy one does */
    double st[6], idx[6], pst[6], pidx[6];
    for (int k = 0; k < 6; k++)
        st[k] = pst[k] = INFINITY;
    for (int r = 0; r < repeat; r++) {
        double one[6], pone[6];
        if (staged(rec, S, 0, one, idx) != 0 || staged(rec, S, 1, pone, pidx) != 0) {
            fprintf(stderr, "bench_chain: %s\n", gb_error_message());
            return 65;
        }
        for (int k = 0; k < 6; k++) {
            st[k] = fmin(st[k], one[k]);
            pst[k] = fmin(pst[k], pone[k]);
        }
    }
    double plain_chain = 0.0;
    for (int k = 0; k < 6; k++)
        plain_chain += pst[k];
    printf("  stages (CPU time): edges + pulse check + theta spline %.4f s, IAS + cut-off %.4f s,\n"
           "          angle grid %.4f s, resampler plan %.4f s, resample + TSA 6 channels %.4f s, orders %.4f s\n",
           st[0], st[1], st[2], st[3], st[4], st[5]);
    printf("  index (order 1):");
    for (size_t c = 0; c < res->n_channels; c++)
        printf(" %s %.5f (true %.3f)", res->channels[c].name, res->channels[c].index, amp1((int)c));
    printf("\n");
    printf("C chain doing only what chain_numpy.py does (linear edges, no anti-alias filter), CPU:\n"
           "  %.4f s (tach %.4f, grid %.4f, plan %.4f, resample + TSA %.4f); index:", plain_chain, pst[0],
           pst[2], pst[3], pst[4]);
    for (int c = 0; c < 6; c++)
        printf(" %.5f", pidx[c]);
    printf("\n");
    printf("what differs: the C chain finds the pulse levels from a histogram with hysteresis and\n"
           "  refines each edge on the band-limited signal (64-tap sinc + Newton; numpy: linear\n"
           "  crossing of the min/max midpoint), checks for missing/extra pulses and the spline's\n"
           "  monotonicity, inverts theta(t) exactly (numpy: a second spline t(theta)), reads\n"
           "  every channel band-limited on a fine angle grid (M = 1280 points per revolution\n"
           "  here; numpy: cubic spline through the raw samples at S) and removes the orders\n"
           "  above S/2 there (the anti-alias filter in orders), and checks for NaN/Inf.\n"
           "  Both read only the 7 channels their chain uses (not tach_gear), the same float32\n"
           "  chunks (C inflates with libdeflate, h5py with zlib); numpy builds each float64\n"
           "  channel whole, gb_chain_run_file the tach only, the others a chunk at a time.\n");
    gb_chain_result_destroy(res);
    gb_recording_destroy(rec);

    /* 3. the uncompressed file: the C read becomes a copy, the chain stays */
    c_timing cr;
    gb_recording *rec2 = NULL;
    gb_chain_result *res2 = NULL;
    double t_file_raw, c_file_raw;
    if (c_chain_timed(h5raw, S, repeat, &cr, &rec2, &res2) != 0)
        return 65;
    rc = c_file_timed(h5raw, S, repeat, res2, &t_file_raw, &c_file_raw);
    gb_chain_result_destroy(res2);
    gb_recording_destroy(rec2);
    if (rc != 0)
        return rc == 2 ? 70 : 65;
    const double total_raw = cr.t_read + cr.t_chain;
    printf("C chain on the uncompressed file: gb_chain_run_file %.4f s (same bits); from memory: read\n"
           "  %.4f s, gb_chain_run %.4f s, total %.4f s (wall)\n", t_file_raw, cr.t_read, cr.t_chain,
           total_raw);
    c_timing cw = { NAN, NAN, NAN, NAN, NAN, NAN };
    double t_file_wav = NAN, c_file_wav = NAN;
    if (float32) {
        if (c_chain_timed(wav, S, repeat, &cw, &rec2, &res2) != 0)
            return 65;
        rc = c_file_timed(wav, S, repeat, res2, &t_file_wav, &c_file_wav);
        gb_chain_result_destroy(res2);
        gb_recording_destroy(rec2);
        if (rc != 0)
            return rc == 2 ? 70 : 65;
        /* a WAV is interleaved: gb_chain_run_file reads it in ranges through a cache of whole frames */
        printf("C chain on the WAV file:          gb_chain_run_file %.4f s (same bits; read in ranges); from\n"
               "  memory: read %.4f s, gb_chain_run %.4f s, total %.4f s (wall)\n", t_file_wav, cw.t_read,
               cw.t_chain, cw.t_read + cw.t_chain);
    }
    /* the C read of what h5py reads, for the read comparison below */
    const double t_read7 = c_read_used_timed(h5, repeat), t_read7_raw = c_read_used_timed(h5raw, repeat);

    if (python) {
        double pt, pc, pct, pcc, pr, qt, qc, qct, qcc, qr;
        printf("numpy/scipy, deflated file:\n");
        run_python(h5, S, repeat, 0, &pt, &pc, &pct, &pcc, &pr);
        printf("numpy/scipy with the C chain's anti-alias filter (scipy.signal.oaconvolve), deflated file:\n");
        double at, ac, act, acc, ar;
        run_python(h5, S, repeat, 1, &at, &ac, &act, &acc, &ar);
        printf("numpy/scipy, uncompressed file:\n");
        run_python(h5raw, S, repeat, 0, &qt, &qc, &qct, &qcc, &qr);
        double wt = NAN, wc, wct, wcc, wr;
        if (float32) {
            printf("numpy/scipy, WAV file (scipy.io.wavfile):\n");
            run_python(wav, S, repeat, 0, &wt, &wc, &wct, &wcc, &wr);
        }
        if (isfinite(pt) && isfinite(qt)) {
            /* read + chain is gb_chain_run_file, which reads what numpy reads; the
             * bracketed lines: read whole (8 channels) + gb_chain_run, as before it */
            double ratio = pt / t_file, ratio_raw = qt / t_file_raw;
            printf("ratio numpy / C, read + chain, uncompressed file: %.1fx wall, %.1fx CPU "
                   "(target >= %.0fx: %s)\n", ratio_raw, qct / c_file_raw, TARGET_RATIO,
                   ratio_raw >= TARGET_RATIO ? "met" : "NOT met");
            printf("  (from memory, read + gb_chain_run:              %.1fx wall, %.1fx CPU)\n",
                   qt / total_raw, qct / (cr.c_read + cr.c_chain));
            if (isfinite(wt)) {
                printf("ratio numpy / C, read + chain, WAV file:          %.1fx wall, %.1fx CPU "
                       "(target >= %.0fx: %s)\n", wt / t_file_wav, wct / c_file_wav, TARGET_RATIO,
                       wt / t_file_wav >= TARGET_RATIO ? "met" : "NOT met");
                printf("  (from memory, read + gb_chain_run:              %.1fx wall, %.1fx CPU)\n",
                       wt / (cw.t_read + cw.t_chain), wct / (cw.c_read + cw.c_chain));
            }
            printf("ratio numpy / C, read + chain, deflated file:     %.1fx wall, %.1fx CPU "
                   "(target >= %.0fx: %s)\n", ratio, pct / c_file, TARGET_RATIO,
                   ratio >= TARGET_RATIO ? "met" : "NOT met");
            printf("  (from memory, read + gb_chain_run:              %.1fx wall, %.1fx CPU)\n",
                   pt / total, pct / ctotal);
            if (isfinite(t_file2))
                printf("ratio numpy (one core) / C on two cores, read + chain, deflated file: %.1fx wall "
                       "(target >= %.0fx: %s)\n", pt / t_file2, TARGET_RATIO_2CORES,
                       pt / t_file2 >= TARGET_RATIO_2CORES ? "met" : "NOT met");
            if (isfinite(at))
                printf("  numpy with the same anti-alias filter as C:     %.1fx wall, %.1fx CPU "
                       "(target >= %.0fx: %s)\n", at / t_file, act / c_file, TARGET_RATIO,
                       at / t_file >= TARGET_RATIO ? "met" : "NOT met");
            printf("ratio numpy / C, chain only (the same in both):   %.1fx wall, %.1fx CPU (target >= %.0fx: %s)\n",
                   pc / t_chain, pcc / c_chain, TARGET_RATIO, pc / t_chain >= TARGET_RATIO ? "met" : "NOT met");
            printf("ratio numpy / C doing the same work, chain only:  %.1fx CPU\n", pcc / plain_chain);
            /* the read inside gb_chain_run_file is not timed apart: gb_recording_read of
             * the same 7 channels stands for it */
            printf("read of the 7 channels used, deflated file: C %.4f s (libdeflate), h5py %.4f s (zlib):\n"
                   "  about %.0f %% of gb_chain_run_file, so that file's ratio stops near numpy total / C\n"
                   "  read = %.1fx even with a free chain; uncompressed: C %.4f s, h5py %.4f s\n",
                   t_read7, pr, 100.0 * t_read7 / t_file, pt / t_read7, t_read7_raw, qr);
        }
    }
    if (keep == NULL) {
        unlink(h5);
        unlink(h5raw);
        unlink(wav);
        unlink(wavside);
        rmdir(dir);
    }
    return 0;
}
