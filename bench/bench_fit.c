/* bench_fit: a 4-parameter calibration of the shipped 9-test campaign
 * (datasets/campaign/campaign.ini, docs/fit.md) against its target of 60 s on this
 * 2-core machine, and where each identifiable parameter lands against the synthetic
 * campaign's true gearbox (datasets/campaign/README.md) relative to its reported 2 sigma.
 * usage: bench_fit [--campaign FILE] [--jobs N] [--max-iter N] [--free KEY[=LO:HI]]...
 *                  [--terms te,shapes,trends] [--set S.K=V]... [--fd-step H] [--max-order K]
 *                  [--line-hz F] [--no-periodic]
 * Default free parameters: inertia.worm_mass_kg, inertia.gear_mass_kg, friction.mu,
 * stiffness.bearing_worm_y_N_per_m. The default configuration is the fit that is right
 * for this campaign (docs/fit.md, "Speed, and the shipped campaign"): all three terms
 * (the TE weighted by its measured noise per order, docs/fit.md "Weights"; `--terms
 * shapes,trends` leaves it out), the campaign's line frequency, radau5 at rtol 1e-11
 * and atol 1e-16 (set first: a --set overrides them), and periodic records
 * (gb_fit_options.periodic; --no-periodic integrates every simulation's whole record). */
#define _DEFAULT_SOURCE   /* getloadavg */
#include "gearbench/error.h"
#include "gearbench/fit.h"
#include "gearbench/model.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "bench_clock.h"

#define TARGET_S 60.0

/* the synthetic campaign's true gearbox (datasets/campaign/README.md) */
static const struct { const char *key; double value; } TRUTH[] = {
    {"inertia.worm_mass_kg", 0.86},
    {"inertia.worm_inertia_kgm2", 6.3e-5},
    {"inertia.gear_mass_kg", 0.95},
    {"inertia.gear_inertia_kgm2", 9.6e-4},
    {"friction.mu", 0.056},
    {"stiffness.bearing_worm_y_N_per_m", 8.5e7},
    {"stiffness.bearing_gear_z_N_per_m", 1.2e8},
};

int main(int argc, char **argv)
{
    const char *campaign = GB_SOURCE_DIR "/datasets/campaign/campaign.ini";
    gb_fit_options opt;
    gb_fit_options_init(&opt);
    const char *frees[GB_FIT_MAX_PARAMS], *sets[40];
    size_t nf = 0, ns = 0;
    /* the tolerances the fit of this campaign needs (docs/fit.md); --set comes after */
    sets[ns++] = "simulation.integrator=radau5";
    sets[ns++] = "simulation.rtol=1e-11";
    sets[ns++] = "simulation.atol=1e-16";
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--campaign") == 0 && i + 1 < argc)
            campaign = argv[++i];
        else if (strcmp(argv[i], "--jobs") == 0 && i + 1 < argc)
            opt.jobs = atoi(argv[++i]);
        else if (strcmp(argv[i], "--max-iter") == 0 && i + 1 < argc)
            opt.max_iter = atoi(argv[++i]);
        else if (strcmp(argv[i], "--free") == 0 && i + 1 < argc && nf < GB_FIT_MAX_PARAMS)
            frees[nf++] = argv[++i];
        else if (strcmp(argv[i], "--set") == 0 && i + 1 < argc && ns < 40)
            sets[ns++] = argv[++i];
        else if (strcmp(argv[i], "--max-order") == 0 && i + 1 < argc)
            opt.max_order = (size_t)atol(argv[++i]);
        else if (strcmp(argv[i], "--line-hz") == 0 && i + 1 < argc)
            opt.line_Hz = atof(argv[++i]);
        else if (strcmp(argv[i], "--no-periodic") == 0)
            opt.periodic = 0;
        else if (strcmp(argv[i], "--fd-step") == 0 && i + 1 < argc)
            opt.fd_step = atof(argv[++i]);
        else if (strcmp(argv[i], "--terms") == 0 && i + 1 < argc) {
            const char *t = argv[++i];
            opt.use_te = strstr(t, "te") != NULL;
            opt.use_shapes = strstr(t, "shapes") != NULL;
            opt.use_trends = strstr(t, "trends") != NULL;
        } else {
            fprintf(stderr, "usage: bench_fit [--campaign FILE] [--jobs N] [--max-iter N] "
                            "[--free KEY[=LO:HI]]... [--terms LIST] [--set S.K=V]... [--fd-step H] "
                            "[--max-order K] [--line-hz F] [--no-periodic]\n");
            return 64;
        }
    }
    if (nf == 0) {
        frees[nf++] = "inertia.worm_mass_kg";
        frees[nf++] = "inertia.gear_mass_kg";
        frees[nf++] = "friction.mu";
        frees[nf++] = "stiffness.bearing_worm_y_N_per_m";
    }
    gb_fit_free fr[GB_FIT_MAX_PARAMS];
    for (size_t k = 0; k < nf; k++)
        if (gb_fit_free_parse(frees[k], &fr[k]) != GB_OK) {
            fprintf(stderr, "bench_fit: %s\n", gb_error_message());
            return 64;
        }
    gb_campaign *c = gb_campaign_load(campaign);
    if (c == NULL) {
        fprintf(stderr, "bench_fit: %s\n", gb_error_message());
        return 66;
    }
    for (size_t i = 0; i < ns; i++)
        if (gb_campaign_set(c, sets[i]) != GB_OK) {
            fprintf(stderr, "bench_fit: %s\n", gb_error_message());
            gb_campaign_destroy(c);
            return 78;
        }
    double load0[1] = {NAN}, load1[1] = {NAN};
    if (getloadavg(load0, 1) != 1)
        load0[0] = NAN;
    double w0 = now(), c0 = cpu_seconds();
    gb_fit_result *r = NULL;
    int rc = gb_fit_run(c, fr, nf, &opt, &r);
    double wall = now() - w0, cpu = cpu_seconds() - c0;
    if (rc != GB_OK) {
        fprintf(stderr, "bench_fit: %s\n", gb_error_message());
        gb_campaign_destroy(c);
        return 70;
    }
    if (getloadavg(load1, 1) != 1)
        load1[0] = NAN;
    printf("bench_fit: %zu-parameter fit of %s (%zu tests), %d threads\n", nf, campaign, c->n_tests, r->jobs);
    printf("  terms %s%s%s, %s rtol %g atol %g, %s records\n", opt.use_te ? "te " : "",
           opt.use_shapes ? "shapes " : "", opt.use_trends ? "trends" : "",
           gb_integrator_name(c->params.integrator), c->params.rtol, c->params.atol,
           opt.periodic ? "periodic" : "whole");
    printf("  %s after %zu iterations, %zu model evaluations (%zu simulations)\n", r->status,
           r->iterations, r->n_evals, r->n_evals * c->n_tests);
    printf("  chi2 %.6g -> %.6g, reduced %.4g on %zu dof\n", r->chi2_start, r->chi2, r->reduced_chi2, r->dof);
    printf("  time: %.1f s wall (target %.0f s: %s), %.1f s CPU; load average %.2f -> %.2f\n\n", wall,
           TARGET_S, wall <= TARGET_S ? "met" : "MISSED", cpu, load0[0], load1[0]);
    printf("  %-36s %11s %11s %10s %11s %9s  %s\n", "parameter", "start", "value", "stderr", "truth",
           "|err|/2s", "identifiable");
    for (size_t k = 0; k < r->n_params; k++) {
        const gb_fit_param *p = &r->params[k];
        double truth = NAN;
        for (size_t t = 0; t < sizeof TRUTH / sizeof TRUTH[0]; t++)
            if (strcmp(TRUTH[t].key, p->key) == 0)
                truth = TRUTH[t].value;
        if (isnan(truth) && strncmp(p->key, "stiffness.bearing_", 18) == 0)
            truth = 1e8;   /* the directions the true gearbox leaves at k_b */
        double ratio = fabs(p->value - truth) / (2.0 * p->std_error);
        printf("  %-36s %11.5g %11.5g %10.3g %11.5g %9.3g  %s%s\n", p->key, p->start, p->value,
               p->std_error, truth, ratio, p->identifiable ? "yes" : "no: ",
               p->identifiable ? (ratio <= 1.0 ? " (within 2 sigma)" : " (OUTSIDE 2 sigma)") : p->reason);
    }
    double tsum = 0.0;
    for (size_t i = 0; i < r->n_evals; i++)
        tsum += r->evals[i].seconds;
    printf("\n  simulations and chains: %.1f s summed over the evaluations (%.2f s per evaluation)\n", tsum,
           r->n_evals ? tsum / (double)r->n_evals : 0.0);
    /* check 1 before and after: the validation of the start and of the calibrated model */
    gb_validate_options vo;
    gb_validate_options_init(&vo);
    vo.jobs = opt.jobs;
    gb_campaign after_c = *c;
    after_c.params = r->calibrated;
    gb_validation *vb = gb_validate_run(c, &vo), *va = gb_validate_run(&after_c, &vo);
    if (vb != NULL && va != NULL) {
        printf("\n  check 1 correlations, before -> after (TE; channel pairs' lowest):\n");
        size_t worse = 0;
        for (size_t i = 0; i < vb->n_tests; i++) {
            const gb_test_result *b = &vb->tests[i], *a = &va->tests[i];
            double cb = INFINITY, ca = INFINITY;
            for (size_t k = 0; k < c->n_pairs; k++) {
                cb = fmin(cb, b->pairs[k].shape.correlation);
                ca = fmin(ca, a->pairs[k].shape.correlation);
                worse += a->pairs[k].shape.correlation < b->pairs[k].shape.correlation;
            }
            worse += a->te.correlation < b->te.correlation;
            printf("  %-16s TE %.5f -> %.5f   channels %.5f -> %.5f\n", b->test->name, b->te.correlation,
                   a->te.correlation, cb, ca);
        }
        printf("  %zu of %zu check-1 correlations lower after the fit\n", worse, vb->n_tests * (1 + c->n_pairs));
    } else {
        fprintf(stderr, "bench_fit: validation: %s\n", gb_error_message());
    }
    gb_validation_destroy(vb);
    gb_validation_destroy(va);
    gb_fit_result_destroy(r);
    gb_campaign_destroy(c);
    return 0;
}
