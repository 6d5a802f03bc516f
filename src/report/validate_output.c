/* A validation run and its outputs in one folder (gearbench/results.h): the report
 * layer drives the run (gb_validate_run computes everything in memory) and then writes
 * results.json, the CSV tables and report.html into an output folder published in one
 * piece (gb_output_dir, gearbench/output.h). */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <stdio.h>

int gb_validate_to_dir(const gb_campaign *c, const char *dir, const gb_validate_options *opt,
                       gb_validation **out)
{
    if (out != NULL)
        *out = NULL;
    gb_validate_options defaults;
    if (opt == NULL) {
        gb_validate_options_init(&defaults);
        opt = &defaults;
    }
    /* fail on an unwritable output before any work */
    gb_output_dir *od = gb_output_dir_begin(dir);
    if (od == NULL)
        return gb_error_code();
    gb_validation *v = gb_validate_run(c, opt);
    if (v == NULL) {
        int rc = gb_error_code();
        gb_output_dir_abort(od);
        return rc;
    }
    const char *version = opt->tool_version ? opt->tool_version : "gearbench " GB_VERSION;
    char path[GB_PATH_MAX];
    const char *tmp = gb_output_dir_temp(od);
    int rc = GB_OK;
    json_t *doc = gb_validation_json(v, 1, version);
    if (doc == NULL)
        rc = gb_error_set(GB_ENOMEM, "out of memory");
    if (rc == GB_OK) {
        snprintf(path, sizeof path, "%s/results.json", tmp);
        rc = gb_json_write_file(doc, path);
    }
    json_decref(doc);
    if (rc == GB_OK)
        rc = gb_validation_write_csv(v, tmp);
    if (rc == GB_OK && opt->write_report) {
        snprintf(path, sizeof path, "%s/report.html", tmp);
        rc = gb_validation_write_report(v, path, version, opt->date);
    }
    if (rc == GB_OK)
        rc = gb_output_dir_commit(od);
    else
        gb_output_dir_abort(od);
    if (rc != GB_OK) {
        gb_validation_destroy(v);
        return rc;
    }
    rc = GB_OK;
    if (!v->pass)
        rc = gb_error_set(GB_ECHECK, "%zu of %zu checks failed their tolerances (see '%s/%s')",
                          v->failed, v->checks, dir, opt->write_report ? "report.html" : "results.json");
    if (out != NULL)
        *out = v;
    else
        gb_validation_destroy(v);
    return rc;
}
