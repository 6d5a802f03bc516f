/* bench_ordermap: `gearbench ordermap` of a 60 s x 8 channel 25.6 kHz run-up (600 ->
 * 3000 rpm) against its numpy/scipy twin (bench/ordermap_numpy.py), each as a whole
 * process from start-up to its JSON document (the target: at least 30x). The recording:
 * tach_worm (25 ppr) and tach_gear (215 ppr) pulse trains from gb_pulse_synthesize, six
 * accelerometers of known worm orders (1 to 30, one fractional), a 50 Hz line and noise,
 * written as HDF5 (float32, deflated, what the writer does). Both sides map the six
 * accelerometers at the default 50 orders, resolution 0.25, 50 % overlap; the C side
 * on every core (no -j) and on one (-j 1). Wall clock, best of --repeat runs.
 * usage: bench_ordermap [--repeat N] [--gearbench PATH] [--keep DIR] */
#include "bench_clock.h"
#include <sys/resource.h>
#include "gearbench/error.h"
#include "gearbench/recording.h"
#include "gearbench/tach.h"

#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define FS 25600.0
#define DUR 60.0
#define RPM0 600.0
#define RPM1 3000.0
#define TARGET 30.0

static double theta(double t)
{
    const double f0 = RPM0 / 60.0, f1 = RPM1 / 60.0;
    return 0.1 + 2.0 * M_PI * (f0 * t + 0.5 * (f1 - f0) / DUR * t * t);
}

static int make_recording(const char *path)
{
    const size_t n = (size_t)(DUR * FS);
    const double rate = 5000.0;
    const size_t nth = (size_t)(DUR * rate) + 10;
    double *th = malloc(nth * sizeof *th), *x = malloc(n * sizeof *x);
    gb_recording *rec = gb_recording_create();
    if (th == NULL || x == NULL || rec == NULL)
        return GB_ENOMEM;
    int rc = GB_OK;
    const int pprs[2] = { 25, 215 };
    const char *tachs[2] = { "tach_worm", "tach_gear" };
    for (int k = 0; k < 2 && rc == GB_OK; k++) {
        for (size_t i = 0; i < nth; i++)
            th[i] = theta((double)i / rate) * (k == 0 ? 1.0 : 1.0 / 30.0);
        gb_pulse_synth_options so;
        gb_pulse_synth_options_init(&so, pprs[k]);
        rc = gb_pulse_synthesize(th, nth, rate, x, n, FS, &so, NULL, NULL);
        if (rc == GB_OK)
            rc = gb_recording_add(rec, tachs[k], "V", FS, x, n);
        if (rc == GB_OK)
            rc = gb_recording_set_ppr(rec, (size_t)k, pprs[k]);
    }
    const double orders[6] = { 1.0, 2.0, 3.57, 12.0, 24.0, 30.0 };
    unsigned long long seed = 12345;
    for (int c = 0; c < 6 && rc == GB_OK; c++) {
        for (size_t i = 0; i < n; i++) {
            double t = (double)i / FS, tt = theta(t), v = 0.02 * cos(2.0 * M_PI * 50.0 * t);
            for (int j = 0; j < 6; j++)
                v += (0.2 + 0.1 * ((c + j) % 5)) * cos(orders[j] * tt + 0.3 * j + c);
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            v += 0.01 * ((double)(seed >> 11) / 9007199254740992.0 - 0.5);
            x[i] = v;
        }
        char name[32];
        snprintf(name, sizeof name, "acc_%d", c + 1);
        rc = gb_recording_add(rec, name, "m/s2", FS, x, n);
    }
    gb_write_options wo = { .format = GB_FORMAT_HDF5, .float32 = 1, .deflate_level = -1 };
    if (rc == GB_OK)
        rc = gb_recording_write(rec, path, &wo);
    gb_recording_destroy(rec);
    free(th);
    free(x);
    return rc;
}

/* user + system CPU seconds of the children waited for so far */
static double children_cpu(void)
{
    struct rusage ru;
    getrusage(RUSAGE_CHILDREN, &ru);
    return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec + (double)ru.ru_stime.tv_sec +
           1e-6 * (double)ru.ru_stime.tv_usec;
}

/* the wall time and CPU time (every thread) of one shell command run to completion,
 * the best of `repeat` runs each; NAN when it fails */
static void best_of(const char *cmd, int repeat, double *wall, double *cpu)
{
    *wall = *cpu = INFINITY;
    fflush(stdout);
    for (int i = 0; i < repeat; i++) {
        double c0 = children_cpu(), t0 = now();
        int st = system(cmd);
        double t = now() - t0, c = children_cpu() - c0;
        if (st != 0) {
            *wall = *cpu = NAN;
            return;
        }
        *wall = fmin(*wall, t);
        *cpu = fmin(*cpu, c);
    }
}

int main(int argc, char **argv)
{
    int repeat = 3;
    const char *exe = NULL, *keep = NULL;
    char exe_buf[4096];
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
            repeat = atoi(argv[++i]);
        else if (strcmp(argv[i], "--gearbench") == 0 && i + 1 < argc)
            exe = argv[++i];
        else if (strcmp(argv[i], "--keep") == 0 && i + 1 < argc)
            keep = argv[++i];
        else {
            fprintf(stderr, "usage: bench_ordermap [--repeat N] [--gearbench PATH] [--keep DIR]\n");
            return 64;
        }
    }
    if (repeat < 1)
        repeat = 1;
    if (exe == NULL) {
        char self[4096];
        snprintf(self, sizeof self, "%s", argv[0]);
        snprintf(exe_buf, sizeof exe_buf, "%s/gearbench", dirname(self));
        exe = exe_buf;
    }
    char dir[] = "/tmp/bench_ordermap.XXXXXX";
    const char *d = keep != NULL ? keep : mkdtemp(dir);
    if (d == NULL) {
        perror("mkdtemp");
        return 73;
    }
    char h5[4200], cmd[9000];
    snprintf(h5, sizeof h5, "%s/runup.h5", d);
    double t0 = now();
    if (make_recording(h5) != GB_OK) {
        fprintf(stderr, "bench_ordermap: %s\n", gb_error_message());
        return 70;
    }
    printf("recording: 60 s x 8 channels at 25.6 kHz, 600 -> 3000 rpm, HDF5 float32 deflated (%.2f s to "
           "make)\n", now() - t0);
    printf("map: 6 accelerometers, orders 0..50 at 1/4, 50 %% overlap, automatic speed bins; whole processes, "
           "best of %d (wall clock)\n", repeat);
    snprintf(cmd, sizeof cmd, "'%s' ordermap '%s' --tach tach_worm --json > '%s/c.json'", exe, h5, d);
    double tc, cc, tc1, cc1, tp, cp;
    best_of(cmd, repeat, &tc, &cc);
    snprintf(cmd, sizeof cmd, "'%s' ordermap '%s' --tach tach_worm --json -j 1 > '%s/c1.json'", exe, h5, d);
    best_of(cmd, repeat, &tc1, &cc1);
    snprintf(cmd, sizeof cmd, "cmp -s '%s/c.json' '%s/c1.json'", d, d);
    int same = system(cmd) == 0;
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s/bench/ordermap_numpy.py' '%s' tach_worm 50 0.25 '%s/py.json' "
                              "2>/dev/null", GB_SOURCE_DIR, h5, d);
    best_of(cmd, repeat, &tp, &cp);
    printf("                                 wall clock   CPU time (every thread)\n");
    printf("  gearbench ordermap, all cores  %8.3f s   %8.3f s\n", tc, cc);
    printf("  gearbench ordermap, one core   %8.3f s   %8.3f s   (the same bytes as all cores: %s)\n", tc1,
           cc1, same ? "yes" : "NO");
    printf("  numpy/scipy twin               %8.3f s   %8.3f s\n", tp, cp);
    double ratio = tp / tc;
    printf("  speed-up, wall clock           %8.1f x   target >= %.0f x: %s\n", ratio, TARGET,
           isfinite(ratio) && ratio >= TARGET ? "met" : "NOT met");
    printf("  speed-up, CPU time             %8.1f x   (one core: %.1f x; the wall clock of a loaded "
           "machine: see uptime)\n", cp / cc, cp / cc1);
    /* the two maps side by side: the same bins, amplitudes to the interpolation's and the
     * twin's missing anti-aliasing (the noise above S/2 orders folds in numpy) */
    snprintf(cmd, sizeof cmd,
             "/usr/bin/python3 -c \"import json, numpy as np\n"
             "a, b = json.load(open('%s/c.json')), json.load(open('%s/py.json'))\n"
             "same = a['rpm'] == b['rpm']\n"
             "e = max(float(np.max(np.abs(np.array(a['channels'][n]['amplitude']) - "
             "np.array(b['channels'][n]['amplitude'])))) for n in a['channels']) if same else float('nan')\n"
             "print('  maps: %%d speed bins, the same in both: %%s; largest difference %%.2e m/s2' %% "
             "(len(a['rpm']), same, e))\"",
             d, d);
    fflush(stdout);
    if (system(cmd) != 0)
        printf("  maps: could not compare\n");
    if (keep == NULL) {
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", d);
        if (system(cmd) != 0)
            fprintf(stderr, "bench_ordermap: could not remove %s\n", d);
    }
    return 0;
}
