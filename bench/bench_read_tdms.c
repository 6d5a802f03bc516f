/* Benchmark of the NI TDMS reader (src/io/recording_tdms.c): gb_recording_read of a
 * 60 s x 8 channel x 25.6 kHz recording stored as TDMS (float32 and double, contiguous
 * and interleaved, one segment a second as a DAQ program writes them: the first with
 * the metadata, the others raw data only) against the same data in our HDF5 (float32,
 * shuffle + deflate 4: what gb_recording_write writes with --float32). Target: TDMS
 * <= 1.5 x HDF5's time. Best of 7 rounds that read each file once, the files in the
 * page cache.
 * `bench_read_tdms long [minutes]` also runs the chain (gb_chain_run_file) on a
 * 10-minute TDMS recording (float32, interleaved) in a child process and reports its
 * peak RSS beside the channel data as doubles: the file is never held whole.
 * usage: bench_read_tdms [long [minutes]] [folder (default $TMPDIR or /tmp)] */
#include "gearbench/dsp.h"
#include "gearbench/chain.h"
#include "gearbench/error.h"
#include "gearbench/recording.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include "bench_clock.h"

enum { N_CHANNELS = 8, ROUNDS = 7 };
static const double RATE = 25600.0;
static const char *NAMES[N_CHANNELS] = { "tach_worm", "tach_gear", "acc_worm_x", "acc_worm_y",
                                         "acc_worm_z", "acc_gear_x", "acc_gear_y", "acc_gear_z" };


/* Channel c, sample i: two 0/5 V tach pulse trains, accelerometer-like sines + noise. */
static double sample(int c, size_t i, unsigned long long *s)
{
    const double t = (double)i / RATE;
    if (c < 2) {
        const double ppr = c == 0 ? 25.0 : 215.0 / 43.0;
        return fmod(20.0 * t * ppr, 1.0) < 0.5 ? 5.0 : 0.0;
    }
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    const double noise = (double)(*s >> 11) * (1.0 / 9007199254740992.0) - 0.5;
    return 2.0 * sin(2.0 * M_PI * 20.0 * t * (c + 1)) + 0.3 * sin(2.0 * M_PI * 860.0 * t) + 0.2 * noise;
}

static gb_recording *make_recording(size_t n)
{
    gb_recording *rec = gb_recording_create();
    unsigned long long s = 0x9E3779B97F4A7C15ULL;
    for (int c = 0; rec != NULL && c < N_CHANNELS; c++) {
        double *x = malloc(n * sizeof *x);
        if (x == NULL) {
            gb_recording_destroy(rec);
            return NULL;
        }
        for (size_t i = 0; i < n; i++)
            x[i] = sample(c, i, &s);
        if (gb_recording_add_owned(rec, NAMES[c], c < 2 ? "V" : "m/s^2", RATE, x, n) != GB_OK) {
            gb_recording_destroy(rec);
            return NULL;
        }
        if (c < 2)
            gb_recording_set_ppr(rec, (size_t)c, c == 0 ? 25 : 215);
    }
    return rec;
}

/* ---- a small TDMS writer (little-endian host), as a DAQ program writes: one segment
 * a second, metadata in the first only ---- */

typedef struct buf { unsigned char *p; size_t n, cap; } buf;

static void put(buf *b, const void *s, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = 2 * (b->n + n);
        b->p = realloc(b->p, b->cap);
        if (b->p == NULL)
            abort();
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
}
static void u32(buf *b, uint32_t v) { put(b, &v, 4); }
static void u64(buf *b, uint64_t v) { put(b, &v, 8); }
static void str(buf *b, const char *s) { u32(b, (uint32_t)strlen(s)); put(b, s, strlen(s)); }

static void lead_in(FILE *fp, uint32_t toc, uint64_t meta, uint64_t raw)
{
    buf b = { 0 };
    put(&b, "TDSm", 4);
    u32(&b, toc);
    u32(&b, 4713);
    u64(&b, meta + raw);
    u64(&b, meta);
    fwrite(b.p, 1, b.n, fp);
    free(b.p);
}

/* fn(rec) as TDMS: values as float32 (f32) or double, interleaved or contiguous,
 * per_seg samples of every channel in each segment; the channel values come from
 * gen(c, i) so that a long file needs no recording in memory. */
static int write_tdms(const char *fn, size_t n, size_t per_seg, int f32, int inter,
                      double (*gen)(void *, int, size_t), void *ctx)
{
    FILE *fp = fopen(fn, "wb");
    if (fp == NULL)
        return -1;
    const size_t size = f32 ? 4 : 8;
    unsigned char *raw = malloc(per_seg * N_CHANNELS * size);
    for (size_t s0 = 0; s0 < n; s0 += per_seg) {
        const size_t m = n - s0 < per_seg ? n - s0 : per_seg;
        buf meta = { 0 };
        uint32_t toc = 1u << 3 | (inter ? 1u << 5 : 0);
        if (s0 == 0 || m != per_seg) {
            toc |= 1u << 1 | (s0 == 0 ? 1u << 2 : 0);
            u32(&meta, s0 == 0 ? N_CHANNELS + 2 : N_CHANNELS);
            if (s0 == 0) {
                str(&meta, "/"); u32(&meta, 0xFFFFFFFF); u32(&meta, 0);
                str(&meta, "/'bench'"); u32(&meta, 0xFFFFFFFF); u32(&meta, 0);
            }
            for (int c = 0; c < N_CHANNELS; c++) {
                char p[64];
                snprintf(p, sizeof p, "/'bench'/'%s'", NAMES[c]);
                str(&meta, p);
                u32(&meta, 20); u32(&meta, f32 ? 9 : 10); u32(&meta, 1); u64(&meta, m);
                if (s0 == 0) {
                    u32(&meta, 3);
                    double inc = 1.0 / RATE;
                    str(&meta, "wf_increment"); u32(&meta, 10); put(&meta, &inc, 8);
                    str(&meta, "unit_string"); u32(&meta, 0x20); str(&meta, c < 2 ? "V" : "m/s^2");
                    str(&meta, "ppr"); u32(&meta, 3); u32(&meta, c == 0 ? 25 : c == 1 ? 215 : 0);
                } else {
                    u32(&meta, 0);
                }
            }
        }
        for (int c = 0; c < N_CHANNELS; c++)
            for (size_t k = 0; k < m; k++) {
                const double v = gen(ctx, c, s0 + k);
                const size_t at = inter ? (k * N_CHANNELS + (size_t)c) : ((size_t)c * m + k);
                if (f32) {
                    float f = (float)v;
                    memcpy(raw + at * 4, &f, 4);
                } else {
                    memcpy(raw + at * 8, &v, 8);
                }
            }
        lead_in(fp, toc, meta.n, (uint64_t)m * N_CHANNELS * size);
        if (meta.n)
            fwrite(meta.p, 1, meta.n, fp);
        fwrite(raw, size, m * N_CHANNELS, fp);
        free(meta.p);
    }
    free(raw);
    return fclose(fp) == 0 ? 0 : -1;
}

static double from_rec(void *ctx, int c, size_t i)
{
    gb_channel ch;
    gb_recording_channel(ctx, (size_t)c, &ch);
    return ch.data[i];
}

typedef struct gen_state { unsigned long long s[N_CHANNELS]; } gen_state;

static double from_formula(void *ctx, int c, size_t i)
{
    return sample(c, i, &((gen_state *)ctx)->s[c]);
}

static double read_once(const char *fn, size_t n_expect)
{
    const double t0 = now();
    gb_recording *r = gb_recording_read(fn, NULL);
    const double t = now() - t0;
    if (r == NULL) {
        fprintf(stderr, "bench_read_tdms: %s\n", gb_error_message());
        exit(1);
    }
    gb_channel c;
    gb_recording_channel(r, 7, &c);
    if (gb_recording_count(r) != N_CHANNELS || c.length != n_expect) {
        fprintf(stderr, "bench_read_tdms: %s: wrong shape\n", fn);
        exit(1);
    }
    gb_recording_destroy(r);
    return t;
}

/* The chain on a long recording in a child: its wall time and peak RSS. */
static void chain_child(const char *fn, double *secs, double *rss_mb)
{
    int fd[2];
    if (pipe(fd) != 0)
        exit(1);
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        gb_chain_options opt;
        gb_chain_options_init(&opt);
        opt.tach = "tach_worm";
        const double t0 = now();
        gb_chain_result *res = gb_chain_run_file(fn, NULL, &opt);
        double out[2] = { now() - t0, 0 };
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        out[1] = res != NULL ? (double)ru.ru_maxrss / 1024.0 : -1.0;
        if (res == NULL)
            fprintf(stderr, "bench_read_tdms: chain on %s: %s\n", fn, gb_error_message());
        if (write(fd[1], out, sizeof out) != (ssize_t)sizeof out)
            _exit(1);
        _exit(0);
    }
    close(fd[1]);
    double in[2] = { -1, -1 };
    if (read(fd[0], in, sizeof in) != (ssize_t)sizeof in)
        in[1] = -1;
    close(fd[0]);
    waitpid(pid, NULL, 0);
    *secs = in[0];
    *rss_mb = in[1];
}

int main(int argc, char **argv)
{
    int a = 1, do_long = 0;
    double minutes = 10.0;
    if (a < argc && strcmp(argv[a], "long") == 0) {
        do_long = 1;
        a++;
        if (a < argc && atof(argv[a]) > 0) {
            minutes = atof(argv[a]);
            a++;
        }
    }
    const char *dir = a < argc ? argv[a] : getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    /* the long run first, in a child forked while this process is still small: a
     * child's ru_maxrss counts the pages it shares with its parent */
    if (do_long) {
        const size_t nl = (size_t)(minutes * 60.0 * RATE);
        char lf[512];
        snprintf(lf, sizeof lf, "%s/bench_read_tdms.%d.long.tdms", dir, (int)getpid());
        gen_state g;
        for (int c = 0; c < N_CHANNELS; c++)
            g.s[c] = 0x9E3779B97F4A7C15ULL + (unsigned long long)c;
        if (write_tdms(lf, nl, (size_t)RATE, 1, 1, from_formula, &g) != 0) {
            fprintf(stderr, "bench_read_tdms: cannot write %s\n", lf);
            return 1;
        }
        double secs, rss;
        chain_child(lf, &secs, &rss);
        const double doubles_mb = (double)nl * N_CHANNELS * 8.0 / 1e6;
        printf("chain (gb_chain_run_file) on %.0f min x 8 channels TDMS (float32 interleaved, %.0f MB):"
               " %.1f s, peak RSS %.0f MB (the channels as doubles: %.0f MB)\n",
               minutes, (double)nl * N_CHANNELS * 4.0 / 1e6, secs, rss, doubles_mb);
        remove(lf);
        if (rss <= 0)
            return 1;
    }
    const size_t n = (size_t)(60.0 * RATE);
    gb_recording *rec = make_recording(n);
    if (rec == NULL)
        return 1;
    char h5[512], fn[4][512];
    snprintf(h5, sizeof h5, "%s/bench_read_tdms.%d.h5", dir, (int)getpid());
    gb_write_options wo = { .float32 = 1, .deflate_level = 4 };
    if (gb_recording_write(rec, h5, &wo) != GB_OK) {
        fprintf(stderr, "bench_read_tdms: %s\n", gb_error_message());
        return 1;
    }
    static const char *label[4] = { "float32 contiguous", "float32 interleaved", "double contiguous",
                                    "double interleaved" };
    for (int v = 0; v < 4; v++) {
        snprintf(fn[v], sizeof fn[v], "%s/bench_read_tdms.%d.%d.tdms", dir, (int)getpid(), v);
        if (write_tdms(fn[v], n, (size_t)RATE, v < 2, v % 2, from_rec, rec) != 0) {
            fprintf(stderr, "bench_read_tdms: cannot write %s\n", fn[v]);
            return 1;
        }
    }
    gb_recording_destroy(rec);
    printf("read of 60 s x 8 channels x 25.6 kHz (%zu samples), best of 7; target TDMS <= 1.5 x HDF5\n",
           n * N_CHANNELS);
    /* rounds that read every file once, the best of each kept: a machine shared with
     * other work slows all of them alike */
    double best[5] = { 1e30, 1e30, 1e30, 1e30, 1e30 };
    for (int rep = 0; rep < ROUNDS; rep++)
        for (int v = 0; v < 5; v++) {
            const double t = read_once(v == 0 ? h5 : fn[v - 1], n);
            best[v] = t < best[v] ? t : best[v];
        }
    const double t_h5 = best[0];
    printf("  %-34s %7.3f s\n", "HDF5 float32, shuffle + deflate 4", t_h5);
    int ok = 1;
    for (int v = 0; v < 4; v++) {
        const double t = best[v + 1];
        printf("  TDMS %-29s %7.3f s  %.2f x HDF5  (target <= 1.5: %s)\n", label[v], t, t / t_h5,
               t / t_h5 <= 1.5 ? "met" : "MISSED");
        ok &= t / t_h5 <= 1.5;
        if (!getenv("BENCH_KEEP"))
            remove(fn[v]);
    }
    remove(h5);
    return ok ? 0 : 1;
}
