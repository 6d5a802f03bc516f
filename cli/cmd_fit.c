/* `gearbench fit CAMPAIGN --free KEY[=LO:HI] ... -o DIR` (docs/fit.md): calibrate the
 * campaign's model parameters to its bench recordings through the library
 * (gb_fit_to_dir) and print the parameter table (or the JSON summary). The science is
 * in src/validate/fit.c. */
#include "cli.h"
#include "cli_dist.h"
#include "model_options.h"

#include "gearbench/fit.h"
#include "gearbench/output.h"
#include "gearbench/results.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char description[] =
    "Calibrate the model to a bench campaign (docs/fit.md): find the values of the free\n"
    "parameters that make the simulations of every test look most like the bench, by\n"
    "weighted least squares on what the validation compares: the TE TSAs (absolute, m),\n"
    "the shapes of the paired channels' TSAs and the check-2 Index_TSA trends, each\n"
    "residual divided by the bench's measured noise (the spread between revolutions).\n"
    "Each free parameter is bounded by a transform (log-logistic for LO > 0, else\n"
    "logistic), started from the parameter file; the solver is GSL's trust-region\n"
    "Levenberg-Marquardt with geodesic acceleration, the Jacobian by finite differences\n"
    "whose columns run in parallel. Every parameter gets a standard error and an\n"
    "identifiability verdict with its reason: a parameter the data cannot determine is\n"
    "reported as such and keeps its start in the calibrated params.ini.\n"
    "\n"
    "DIR receives fit.json, params.ini (the calibrated parameter file), before/ and after/\n"
    "(the validation of the start and of the calibrated model, as `gearbench validate`\n"
    "writes them) and fit.html, published in one piece.\n"
    "\n"
    "Cluster: under MPI (`mpirun -np N gearbench fit ...` or srun; docs/mpi.md) each\n"
    "evaluation's (column, test) simulations are spread over the N ranks, --jobs threads\n"
    "each; rank 0 prints and writes, and fit.json is the serial run's (times aside).\n";

static const char epilog[] =
    "--free KEY takes the bounds START/10 .. START*10 (within the key's physical range);\n"
    "KEY=LO:HI gives them, in the parameter file's units. Terms: --terms te,shapes,trends.\n"
    "\n"
    "example:\n"
    "  gearbench fit datasets/campaign/campaign.ini --free inertia.worm_mass_kg \\\n"
    "      --free friction.mu=0.01:0.2 --free stiffness.bearing_worm_y_N_per_m -o out/fit\n"
    "\n"
    "exit codes: 0 done, 64 bad option or free parameter (unknown key, LO >= HI, a start\n"
    "outside its bounds), 65 a recording cannot be processed or a model evaluation\n"
    "failed, 66 a file cannot be opened, 73 the output folder cannot be created, 75\n"
    "another gearbench is writing DIR, 78 bad campaign or parameters, 130 cancelled\n";

typedef struct fit_args {
    cli_model_options mo;   /* --params and --set: the start */
    const char *campaign;
    cli_strings frees;
    cli_list terms;
    long jobs, max_iter, max_order;
    int quiet;
    cli_output out;
} fit_args;

static const cli_option options[] = {
    CLI_STRINGS("free", fit_args, frees, "KEY[=LO:HI]", "a free parameter (repeatable), e.g. "
                "inertia.worm_mass_kg=0.5:1.5"),
    CLI_INT("max-iter", 0, fit_args, max_iter, 1, 1000, 0, "N", "at most N iterations (default 25)"),
    CLI_INT("jobs", 'j', fit_args, jobs, 1, 1024, 0, "N", "worker threads (default: all cores)"),
    CLI_LIST("terms", fit_args, terms, "LIST", "the objective's terms: te, shapes, trends (default all)"),
    CLI_INT("max-order", 0, fit_args, max_order, 1, 1 << 23, 0, "K", "the TSAs enter as their orders "
            "1..K (default 40; at most S/2 - 1)"),
    CLI_GROUP(fit_args, out, cli_output_table, "", CLI_OUTPUT_JSON | CLI_OUTPUT_DIR),
    CLI_FLAG("quiet", 0, fit_args, quiet, "no progress bar and no table"),
    CLI_GROUP(fit_args, mo, cli_model_table, "", CLI_MODEL_FILE_ONLY),
    CLI_END_OPTIONS
};
static const cli_positional positionals[] = {
    CLI_ARG("CAMPAIGN", fit_args, campaign, 0, "no campaign file given",
            "the campaign file (INI, docs/validate.md)"),
    CLI_END_ARGS
};

extern const gb_command gb_cmd_fit;

static void print_table(const gb_fit_result *r, const char *dir)
{
    printf("%-40s %12s %12s %10s  %s\n", "parameter", "start", "value", "stderr", "identifiable");
    for (size_t k = 0; k < r->n_params; k++) {
        const gb_fit_param *p = &r->params[k];
        printf("%-40s %12.6g %12.6g %10.3g  %s\n", p->key, p->start, p->value, p->std_error,
               p->identifiable ? "yes" : "NO");
        if (!p->identifiable)
            printf("    %s\n", p->reason);
    }
    printf("\n%s after %zu iterations; chi2 %.6g -> %.6g (reduced %.4g), %zu evaluations, %.1f s\n",
           r->status, r->iterations, r->chi2_start, r->chi2, r->reduced_chi2, r->n_evals, r->seconds);
    printf("-> %s (fit.json, params.ini, before/, after/, fit.html)\n", dir);
}

/* --params F replaces the campaign's parameter file */
static int use_params(const char *cmd, gb_campaign *c, const char *path)
{
    gb_params p;
    gb_params_init(&p);
    if (gb_params_load(&p, path) != GB_OK)
        return cli_fail(cmd, gb_error_code(), NULL);
    char *copy = strdup(path);
    if (copy == NULL)
        return cli_fail(cmd, GB_ENOMEM, "out of memory");
    free(c->params_path);
    c->params_path = copy;
    c->params = p;
    return 0;
}

static int set_terms(const char *cmd, const cli_list *l, gb_fit_options *o)
{
    if (l->n == 0)
        return 0;
    o->use_te = o->use_shapes = o->use_trends = 0;
    for (size_t i = 0; i < l->n; i++) {
        const char *t = l->items[i];
        if (strcmp(t, "te") == 0)
            o->use_te = 1;
        else if (strcmp(t, "shapes") == 0)
            o->use_shapes = 1;
        else if (strcmp(t, "trends") == 0)
            o->use_trends = 1;
        else
            return cli_usage(cmd, "--terms: unknown term '%s' (known: te, shapes, trends)", t);
    }
    return 0;
}

static int run(int argc, char **argv)
{
    const char *cmd = "fit";
    fit_args a = { .jobs = 0, .max_iter = 25, .max_order = GB_RESULTS_MAX_ORDER };
    cli_model_options_init(&a.mo);
    gb_fit_free *fr = NULL;
    gb_campaign *c = NULL;
    const gb_distributor *dist = NULL;
    int rc = cli_dist_begin(cmd, &dist);
    if (rc != 0) {
        cli_model_options_free(&a.mo);
        return rc;
    }
    rc = cli_parse(&gb_cmd_fit, argc, argv, &a);
    if (rc != 0) {
        rc = rc < 0 ? 0 : rc;
        goto done;
    }
    if (a.out.path == NULL) {
        rc = cli_usage(cmd, "no output folder given (-o DIR)");
        goto done;
    }
    if (a.frees.n == 0) {
        rc = cli_usage(cmd, "no free parameter given (--free KEY[=LO:HI])");
        goto done;
    }
    fr = calloc(a.frees.n, sizeof *fr);
    if (fr == NULL) {
        rc = cli_fail(cmd, GB_ENOMEM, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < a.frees.n; i++) {
        if (gb_fit_free_parse(a.frees.v[i], &fr[i]) != GB_OK) {
            rc = cli_usage(cmd, "%s", gb_error_message());
            goto done;
        }
    }
    gb_fit_dir_options opt;
    gb_fit_dir_options_init(&opt);
    opt.fit.jobs = (int)a.jobs;
    opt.fit.max_iter = (int)a.max_iter;
    opt.fit.max_order = (size_t)a.max_order;
    if ((rc = set_terms(cmd, &a.terms, &opt.fit)) != 0)
        goto done;
    opt.fit.distributor = dist;
    if (!a.quiet && !a.out.json && dist->rank == 0) {
        opt.fit.progress = cli_progress;
        opt.fit.progress_user = (void *)"fit";
    }
    c = gb_campaign_load(a.campaign);
    if (c == NULL) {
        rc = cli_fail(cmd, gb_error_code(), NULL);
        goto done;
    }
    if (a.mo.params != NULL && (rc = use_params(cmd, c, a.mo.params)) != 0)
        goto done;
    for (size_t i = 0; i < a.mo.sets.n; i++) {
        if (gb_campaign_set(c, a.mo.sets.v[i]) != GB_OK) {
            rc = cli_fail(cmd, gb_error_code(), "%s%s", gb_error_message(), cli_param_hint(a.mo.sets.v[i]));
            goto done;
        }
    }
    gb_fit_result *r = NULL;
    int status;
    if (dist->size > 1) {
        /* rank 0 writes: that it can is agreed before the work (the others would wait for
         * it in the fit's first gather); the other ranks compute and write nothing */
        int can = GB_OK;
        if (dist->rank == 0) {
            gb_output_dir *od = gb_output_dir_begin(a.out.path);
            can = od == NULL ? gb_error_code() : GB_OK;
            if (od == NULL)
                rc = cli_fail(cmd, can, NULL);
            gb_output_dir_abort(od);
        }
        if (gb_distributor_agree(dist, can) != GB_OK)
            goto done;   /* rank 0 said why, with its exit code; the others end with 0 */
        if (dist->rank > 0) {
            status = gb_fit_run(c, fr, a.frees.n, &opt.fit, &r);
            gb_fit_result_destroy(r);
            rc = 0;   /* the fit's errors are every rank's (agreed): rank 0 reports them */
            goto done;
        }
    }
    status = gb_fit_to_dir(c, fr, a.frees.n, &opt, a.out.path, &r);
    if (status != GB_OK) {
        const char *msg = gb_error_message();
        const char *hint = "";
        if (status == GB_EINVAL && strncmp(msg, "--free ", 7) == 0) {
            /* an unknown key: the nearest known one */
            char key[128];
            snprintf(key, sizeof key, "%s", msg + 7);
            key[strcspn(key, ":= ")] = '\0';
            hint = cli_param_hint(key);
            rc = cli_usage(cmd, "%s%s", msg, hint);
        } else {
            rc = cli_fail(cmd, status, NULL);
        }
        goto done;
    }
    if (a.out.json) {
        json_t *doc = gb_fit_json(r, c, &opt.fit, NULL);
        if (doc != NULL) {
            json_object_del(doc, "evaluations");
            gb_json_set(doc, "output", gb_json_text(a.out.path));
        }
        rc = cli_print_json(cmd, doc);
    } else if (!a.quiet) {
        print_table(r, a.out.path);
        rc = cli_finish_stdout(cmd);
    }
    gb_fit_result_destroy(r);
done:
    gb_campaign_destroy(c);
    free(fr);
    cli_strings_free(&a.frees);
    cli_list_free(&a.terms);
    cli_model_options_free(&a.mo);
    return cli_dist_end(dist, rc);
}

const gb_command gb_cmd_fit = {
    .name = "fit", .summary = "calibrate the model's parameters to a bench campaign (fit.json, params.ini)",
    .synopsis = "CAMPAIGN --free KEY[=LO:HI] ... -o DIR [options]", .description = description,
    .options = options, .positionals = positionals, .epilog = epilog, .run = run};
