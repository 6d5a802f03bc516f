/* bench_validate: the whole validation of a campaign against its target (docs/validate.md:
 * 9 bench recordings processed, 9 simulations processed, the report written in a few
 * seconds on a 2-core machine). Runs datasets/campaign/campaign.ini when it exists, else
 * builds the paper's 3 x 3 campaign (1200/1800/2100 rpm x 4/8/12 N m, Table 4) from
 * simulations of the shipped model (2 s bench recordings at 25.6 kHz, another settling
 * time, bench channel names), and prints the time of each phase next to the target.
 * usage: bench_validate [--campaign FILE] [--jobs N] [--keep DIR] [--build DIR]
 *   --keep DIR   write the outputs to DIR (default /tmp/bench_validate_out)
 *   --build DIR  build the simulated campaign in DIR and keep it (DIR/campaign.ini) */
#include "gearbench/error.h"
#include "gearbench/model.h"
#include "gearbench/bench.h"
#include "gearbench/output.h"
#include "gearbench/results.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include "bench_clock.h"

#define TARGET_TOTAL_S 5.0


static const char *const BENCH_CH[6] = {"acc_worm_x", "acc_worm_y", "acc_worm_z",
                                        "acc_gear_x", "acc_gear_y", "acc_gear_z"};
static const char *const MODEL_CH[6] = {"bearing_worm_x", "bearing_worm_y", "bearing_worm_z",
                                        "bearing_gear_x", "bearing_gear_y", "bearing_gear_z"};

/* A bench recording from a simulation: the tach channels and the bearing forces under
 * accelerometer names. */
static int write_bench(const gb_recording *sim, const char *path)
{
    gb_recording *b = gb_recording_create();
    if (b == NULL)
        return GB_ENOMEM;
    int rc = GB_OK;
    const char *copy[2] = {"tach_worm", "tach_gear"};
    for (int i = 0; i < 2 && rc == GB_OK; i++) {
        gb_channel ch;
        rc = gb_recording_get(sim, copy[i], &ch);
        if (rc == GB_OK)
            rc = gb_recording_add(b, copy[i], "V", ch.sample_rate, ch.data, ch.length);
        if (rc == GB_OK)
            rc = gb_recording_set_ppr(b, (size_t)i, ch.ppr);
    }
    for (int k = 0; k < 6 && rc == GB_OK; k++) {
        gb_channel ch;
        rc = gb_recording_get(sim, MODEL_CH[k], &ch);
        if (rc == GB_OK)
            rc = gb_recording_add(b, BENCH_CH[k], "m/s^2", ch.sample_rate, ch.data, ch.length);
    }
    if (rc == GB_OK)
        rc = gb_recording_write(b, path, NULL);
    gb_recording_destroy(b);
    return rc;
}

/* The paper's Table 4 campaign in dir/campaign.ini. */
static int build_campaign(const char *dir, char *path, size_t n)
{
    static const double rpm[3] = {1200, 1800, 2100}, nm[3] = {4, 8, 12};
    char def[GB_PATH_MAX], buf[GB_PATH_MAX + 64];
    gb_params p;
    gb_params_init(&p);
    if (gb_params_default_path(def, sizeof def) != GB_OK || gb_params_load(&p, def) != GB_OK)
        return gb_error_code();
    snprintf(buf, sizeof buf, "%s/bench", dir);
    mkdir(buf, 0755);
    snprintf(path, n, "%s/campaign.ini", dir);
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return gb_error_set(GB_ECANTCREAT, "cannot create '%s'", path);
    fprintf(f, "[campaign]\nname = bench_validate (paper Table 4, simulated bench)\nparams = %s\n"
            "[pairs]\n", def);
    for (int k = 0; k < 6; k++)
        fprintf(f, "%s = %s\n", BENCH_CH[k], MODEL_CH[k]);
    double t0 = now();
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            gb_params q = p;
            q.worm_speed_rad_s = rpm[i] * 2 * M_PI / 60;
            q.gear_torque_Nm = nm[j];
            q.duration_s = 2.0;
            q.settle_s = 0.137;
            gb_recording *sim = NULL;
            int rc = gb_simulate(&q, &sim, NULL, NULL);
            if (rc == GB_OK) {
                snprintf(buf, sizeof buf, "%s/bench/%.0frpm_%.0fNm.h5", dir, rpm[i], nm[j]);
                rc = write_bench(sim, buf);
            }
            gb_recording_destroy(sim);
            if (rc != GB_OK) {
                fclose(f);
                return rc;
            }
            fprintf(f, "[test %.0frpm_%.0fNm]\nrecording = bench/%.0frpm_%.0fNm.h5\nworm_speed_rpm = %g\n"
                    "gear_torque_Nm = %g\n", rpm[i], nm[j], rpm[i], nm[j], rpm[i], nm[j]);
        }
    }
    fclose(f);
    printf("built a 9-test campaign from simulations in %.2f s: %s\n", now() - t0, path);
    return GB_OK;
}

int main(int argc, char **argv)
{
    const char *campaign = NULL, *keep = NULL, *build = NULL;
    int jobs = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--campaign") == 0 && i + 1 < argc)
            campaign = argv[++i];
        else if (strcmp(argv[i], "--jobs") == 0 && i + 1 < argc)
            jobs = atoi(argv[++i]);
        else if (strcmp(argv[i], "--keep") == 0 && i + 1 < argc)
            keep = argv[++i];
        else if (strcmp(argv[i], "--build") == 0 && i + 1 < argc)
            build = argv[++i];
        else {
            fprintf(stderr, "usage: bench_validate [--campaign FILE] [--jobs N] [--keep DIR] [--build DIR]\n");
            return 64;
        }
    }
    char shipped[GB_PATH_MAX], built[GB_PATH_MAX], work[] = "/tmp/bench_validate.XXXXXX";
    snprintf(shipped, sizeof shipped, "%s/datasets/campaign/campaign.ini", GB_SOURCE_DIR);
    int made_work = 0;
    if (campaign == NULL && build == NULL && access(shipped, R_OK) == 0)
        campaign = shipped;
    if (campaign == NULL) {
        if (build != NULL) {
            if (gb_mkdir_p(build) != GB_OK) {
                fprintf(stderr, "bench_validate: %s\n", gb_error_message());
                return 73;
            }
        } else if (mkdtemp(work) == NULL) {
            perror("mkdtemp");
            return 73;
        } else {
            made_work = 1;
        }
        if (build_campaign(build ? build : work, built, sizeof built) != GB_OK) {
            fprintf(stderr, "bench_validate: %s\n", gb_error_message());
            return gb_exit_code(gb_error_code());
        }
        campaign = built;
    }
    double t0 = now();
    gb_campaign *c = gb_campaign_load(campaign);
    if (c == NULL) {
        fprintf(stderr, "bench_validate: %s\n", gb_error_message());
        return gb_exit_code(gb_error_code());
    }
    double t_load = now() - t0;
    gb_validate_options opt;
    gb_validate_options_init(&opt);
    opt.jobs = jobs;
    double t1 = now();
    gb_validation *v = gb_validate_run(c, &opt);
    double t_run = now() - t1;
    if (v == NULL) {
        fprintf(stderr, "bench_validate: %s\n", gb_error_message());
        return gb_exit_code(gb_error_code());
    }
    char outdir[GB_PATH_MAX];
    snprintf(outdir, sizeof outdir, "%s", keep ? keep : "/tmp/bench_validate_out");
    double t2 = now();
    gb_output_dir *od = gb_output_dir_begin(outdir);
    int rc = od ? GB_OK : gb_error_code();
    char path[GB_PATH_MAX + 32];
    double tj = 0, tc = 0, tr = 0;
    if (rc == GB_OK) {
        double a = now();
        json_t *doc = gb_validation_json(v, 1, NULL);
        snprintf(path, sizeof path, "%s/results.json", gb_output_dir_temp(od));
        rc = doc ? gb_json_write_file(doc, path) : GB_ENOMEM;
        json_decref(doc);
        tj = now() - a;
    }
    if (rc == GB_OK) {
        double a = now();
        rc = gb_validation_write_csv(v, gb_output_dir_temp(od));
        tc = now() - a;
    }
    if (rc == GB_OK) {
        double a = now();
        snprintf(path, sizeof path, "%s/report.html", gb_output_dir_temp(od));
        rc = gb_validation_write_report(v, path, NULL, NULL);
        tr = now() - a;
    }
    if (rc == GB_OK)
        rc = gb_output_dir_commit(od);
    else
        gb_output_dir_abort(od);
    double t_write = now() - t2;
    if (rc != GB_OK) {
        fprintf(stderr, "bench_validate: %s\n", gb_error_message());
        return gb_exit_code(rc);
    }
    double total = now() - t0;
    double sb = 0, ss = 0, sm = 0;
    for (size_t i = 0; i < v->n_tests; i++) {
        sb += v->tests[i].seconds_bench;
        ss += v->tests[i].seconds_sim;
        sm += v->tests[i].seconds_model;
    }
    struct stat st;
    snprintf(path, sizeof path, "%s/report.html", outdir);
    long long report_bytes = stat(path, &st) == 0 ? (long long)st.st_size : -1;
    snprintf(path, sizeof path, "%s/results.json", outdir);
    long long json_bytes = stat(path, &st) == 0 ? (long long)st.st_size : -1;

    printf("campaign %s: %zu tests, %zu pairs, %zu samples/rev, %d threads\n", c->path, v->n_tests,
           c->n_pairs, v->samples_per_rev, v->jobs);
    printf("  %-34s %8.3f s\n", "load campaign + parameters", t_load);
    printf("  %-34s %8.3f s\n", "set-up (inputs, model, tape)", v->seconds_setup);
    printf("  %-34s %8.3f s  (thread time: bench %.3f, simulate %.3f, model %.3f)\n",
           "tests (parallel)", v->seconds_tests, sb, ss, sm);
    printf("  %-34s %8.3f s\n", "check 2 series + findings", v->seconds_checks);
    printf("  %-34s %8.3f s  (results.json %.3f s, %.1f MB; CSV %.3f s; report.html %.3f s, %.1f MB)\n",
           "write outputs", t_write, tj, (double)json_bytes / 1e6, tc, tr, (double)report_bytes / 1e6);
    printf("  %-34s %8.3f s  (run %.3f s)\n", "total", total, t_run);
    printf("target: whole campaign under %.1f s on 2 cores: %s (%.2f s); result %s, %zu/%zu checks failed\n",
           TARGET_TOTAL_S, total <= TARGET_TOTAL_S ? "MET" : "MISSED", total, v->pass ? "PASS" : "FAIL",
           v->failed, v->checks);
    printf("outputs in %s\n", outdir);
    gb_validation_destroy(v);
    gb_campaign_destroy(c);
    if (made_work) {
        char cmd[GB_PATH_MAX + 16];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", work);
        if (system(cmd) != 0)
            fprintf(stderr, "bench_validate: could not remove %s\n", work);
    }
    return 0;
}
