/* Parameter sweeps (src/validate/sweep.c, sweep_report.c): the grid is the Cartesian
 * product in the documented row-major order; every --vary value is checked up front
 * with exact codes; the shards partition any grid exactly; a run in parallel equals
 * the serial run bit for bit; the merge of the shards' written folders restores the
 * unsharded sweep.json, sweep.csv and sweep.html byte for byte, and refuses parts of
 * another grid, overlapping parts and missing points; a failing point is kept with its
 * error; JSON round trips. Short simulations (0.2 s) on the shipped parameters. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/insights.h"
#include "gearbench/model.h"
#include "gearbench/results.h"
#include "gearbench/sample.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void shipped(gb_params *p)
{
    gb_params_init(p);
    char path[4096];
    snprintf(path, sizeof path, "%s/datasets/worm-gear.ini", gb_test_source_dir());
    assert_int_equal(gb_params_load(p, path), GB_OK);
    p->duration_s = 0.2;
}

/* ---- the grid ------------------------------------------------------------------------ */

static void test_grid_order(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    gb_sweep *s = gb_sweep_create(&p);
    assert_non_null(s);
    assert_int_equal(gb_sweep_point_count(s), 1); /* no axes: the base alone */
    assert_int_equal(gb_sweep_add_axis(s, " friction.mu = 0, 0.02 ,0.1"), GB_OK);
    assert_int_equal(gb_sweep_add_axis(s, "operation.worm_speed_rpm=1200,1800"), GB_OK);
    assert_int_equal(gb_sweep_add_axis(s, "friction.normal_force=total,elastic"), GB_OK);
    assert_int_equal(gb_sweep_axis_count(s), 3);
    assert_string_equal(gb_sweep_axis_key(s, 0), "friction.mu");
    assert_string_equal(gb_sweep_axis_value(s, 0, 1), "0.02");
    assert_string_equal(gb_sweep_axis_value(s, 2, 1), "elastic");
    assert_null(gb_sweep_axis_value(s, 0, 3));
    assert_null(gb_sweep_axis_key(s, 3));
    assert_int_equal(gb_sweep_axis_length(s, 3), 0);
    assert_int_equal(gb_sweep_point_count(s), 12);
    static const double mus[3] = {0.0, 0.02, 0.1}, rpms[2] = {1200.0, 1800.0};
    size_t k = 0;
    /* nested loops in the order the axes were added: the last varies fastest */
    for (size_t i = 0; i < 3; i++)
        for (size_t j = 0; j < 2; j++)
            for (size_t l = 0; l < 2; l++, k++) {
                size_t idx[3];
                assert_int_equal(gb_sweep_point_indices(s, k, idx), GB_OK);
                assert_int_equal(idx[0], i);
                assert_int_equal(idx[1], j);
                assert_int_equal(idx[2], l);
                gb_params q;
                assert_int_equal(gb_sweep_point_params(s, k, &q), GB_OK);
                assert_true(q.mu == mus[i]);
                assert_close(q.worm_speed_rad_s, rpms[j] * 2.0 * M_PI / 60.0, 0, 1e-15);
                assert_int_equal(q.normal_force, l ? GB_NORMAL_ELASTIC : GB_NORMAL_TOTAL);
                /* everything else is the base */
                assert_true(q.gear_torque_Nm == p.gear_torque_Nm && q.beta_s == p.beta_s);
            }
    size_t idx[3];
    gb_params q;
    assert_int_equal(gb_sweep_point_indices(s, 12, idx), GB_EINVAL);
    assert_int_equal(gb_sweep_point_params(s, 12, &q), GB_EINVAL);
    gb_sweep_destroy(s);
    gb_sweep_destroy(NULL);
}

static void test_axis_errors(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    gb_sweep *s = gb_sweep_create(&p);
    assert_non_null(s);
    assert_int_equal(gb_sweep_add_axis(s, "friction.nope=1,2"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "friction.nope"));
    assert_int_equal(gb_sweep_add_axis(s, "nosection=1"), GB_ECONFIG);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0.05,abc"), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "abc"));
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0.05,-0.1"), GB_ECONFIG); /* range */
    assert_int_equal(gb_sweep_add_axis(s, "gearbox.hand=right,up"), GB_ECONFIG);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu="), GB_EINVAL);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0,,0.1"), GB_EINVAL);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0,0.1,"), GB_EINVAL);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0.1,0.1"), GB_EINVAL);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu"), GB_EINVAL);
    assert_int_equal(gb_sweep_add_axis(s, "=1,2"), GB_EINVAL);
    assert_int_equal(gb_sweep_axis_count(s), 0); /* nothing half-added */
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0,0.1"), GB_OK);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0.2"), GB_EINVAL); /* twice */
    /* too many points: 1000 x 1000 x 2 > 1e6 */
    char *big = malloc(20000);
    assert_non_null(big);
    strcpy(big, "operation.gear_torque_Nm=");
    for (int i = 0; i < 1000; i++)
        sprintf(big + strlen(big), "%s%d", i ? "," : "", i + 1);
    assert_int_equal(gb_sweep_add_axis(s, big), GB_OK);
    strcpy(big, "operation.worm_speed_rpm=");
    for (int i = 0; i < 1000; i++)
        sprintf(big + strlen(big), "%s%d", i ? "," : "", i + 1);
    assert_int_equal(gb_sweep_add_axis(s, big), GB_EINVAL);
    free(big);
    gb_sweep_destroy(s);
    /* at most 8 axes */
    s = gb_sweep_create(&p);
    static const char *const keys[9] = {"friction.mu=0,0.1", "damping.alpha_per_s=0,1",
                                        "damping.beta_s=1e-5,5e-4",
                                        "operation.gear_torque_Nm=4,8",
                                        "operation.worm_speed_rpm=1200,1800",
                                        "gearbox.hand=right,left", "gearbox.rotation=cw,ccw",
                                        "friction.normal_force=total,elastic",
                                        "inertia.worm_mass_kg=0.8,0.9"};
    for (int i = 0; i < 8; i++)
        assert_int_equal(gb_sweep_add_axis(s, keys[i]), GB_OK);
    assert_int_equal(gb_sweep_add_axis(s, keys[8]), GB_EINVAL);
    assert_int_equal(gb_sweep_point_count(s), 256);
    gb_sweep_destroy(s);
    assert_null(gb_sweep_create(NULL));
    assert_int_equal(gb_sweep_add_axis(NULL, "friction.mu=0"), GB_EINVAL);
}

/* Any grid size, any shard count: each point in exactly one shard, and the shards are
 * (k mod N) + 1 as documented. */
static void test_shards_partition(void **state)
{
    (void)state;
    for (size_t total = 1; total <= 40; total++)
        for (size_t n = 1; n <= 7; n++)
            for (size_t k = 0; k < total; k++) {
                int owners = 0;
                for (size_t s = 1; s <= n; s++)
                    owners += gb_sweep_shard_contains(k, s, n);
                assert_int_equal(owners, 1);
                assert_true(gb_sweep_shard_contains(k, k % n + 1, n));
            }
    assert_false(gb_sweep_shard_contains(0, 0, 2));
    assert_false(gb_sweep_shard_contains(0, 3, 2));
    assert_false(gb_sweep_shard_contains(0, 1, 0));
}

/* ---- runs ---------------------------------------------------------------------------- */

static gb_sweep *small_grid(void)
{
    gb_params p;
    shipped(&p);
    gb_sweep *s = gb_sweep_create(&p);
    assert_non_null(s);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0,0.05"), GB_OK);
    assert_int_equal(gb_sweep_add_axis(s, "operation.gear_torque_Nm=4,8,12"), GB_OK);
    return s;
}

static char *dump(const gb_sweep_result *r)
{
    json_t *doc = gb_sweep_result_json(r);
    assert_non_null(doc);
    char *text = json_dumps(doc, JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    json_decref(doc);
    assert_non_null(text);
    return text;
}

static char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)len + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)len, f), (size_t)len);
    buf[len] = '\0';
    fclose(f);
    *n = (size_t)len;
    return buf;
}

static void assert_same_file(const char *a, const char *b)
{
    size_t na, nb;
    char *x = slurp(a, &na), *y = slurp(b, &nb);
    assert_int_equal(na, nb);
    assert_memory_equal(x, y, na);
    free(x);
    free(y);
}

static int cancel_at_half(double fraction, void *user)
{
    (void)user;
    return fraction >= 0.5;
}

static void test_run_parallel_shards_merge(void **state)
{
    (void)state;
    gb_sweep *s = small_grid();
    gb_sweep_options o;
    gb_sweep_options_init(&o);
    o.jobs = 1;
    gb_sweep_result *serial = NULL, *parallel = NULL;
    assert_int_equal(gb_sweep_run(s, &o, &serial, NULL, NULL), GB_OK);
    assert_int_equal(gb_sweep_result_count(serial), 6);
    assert_int_equal(gb_sweep_result_status(serial), GB_OK);
    /* the analysis the points were computed with, as run */
    assert_int_equal(gb_sweep_result_analysis(serial)->samples_per_rev, o.analysis.samples_per_rev);
    assert_int_equal(gb_sweep_result_analysis(serial)->mesh_order, o.analysis.mesh_order);
    assert_null(gb_sweep_result_analysis(NULL));
    o.jobs = 2;
    assert_int_equal(gb_sweep_run(s, &o, &parallel, NULL, NULL), GB_OK);
    char *a = dump(serial), *b = dump(parallel);
    assert_string_equal(a, b); /* bit for bit: 17 digits round-trip every double */
    free(b);
    for (size_t i = 0; i < 6; i++) {
        const gb_sweep_point *x = gb_sweep_result_point(serial, i),
                             *y = gb_sweep_result_point(parallel, i);
        assert_int_equal(x->index, i);
        assert_memory_equal(&x->result, &y->result, sizeof x->result);
    }

    /* physics on the way: mu = 0 points have no friction; z friction never */
    for (size_t i = 0; i < 6; i++) {
        const gb_sweep_point *pt = gb_sweep_result_point(serial, i);
        for (int bd = 0; bd < 2; bd++) {
            assert_true(pt->result.value[bd][GB_DIR_Z][GB_CONTRIB_FRICTION].mean == 0.0);
            if (i < 3)
                assert_true(pt->result.value[bd][GB_DIR_X][GB_CONTRIB_FRICTION].mean == 0.0);
        }
        /* the mean normal force follows the torque: friction x is proportional to it */
        if (i >= 3) {
            double f4 = gb_sweep_result_point(serial, 3)->result.value[0][0][2].mean;
            assert_close(pt->result.value[0][0][2].mean / f4, (double)(4 * (i - 2)) / 4.0, 0,
                         1e-4);
        }
    }

    /* shards 1..3 of 3, each written and read back, merged: the unsharded files */
    char *dir = gb_test_tmpdir();
    assert_non_null(dir);
    char whole[4096], merged[4096], part[3][4096];
    snprintf(whole, sizeof whole, "%s/whole", dir);
    snprintf(merged, sizeof merged, "%s/merged", dir);
    assert_int_equal(gb_sweep_write(serial, whole), GB_OK);
    gb_sweep_result *parts[3];
    size_t held = 0;
    for (size_t i = 0; i < 3; i++) {
        o.jobs = 2;
        o.shard = i + 1;
        o.shards = 3;
        gb_sweep_result *r = NULL;
        assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_OK);
        size_t sh, shs;
        gb_sweep_result_shard(r, &sh, &shs);
        assert_int_equal(sh, i + 1);
        assert_int_equal(shs, 3);
        for (size_t j = 0; j < gb_sweep_result_count(r); j++) {
            const gb_sweep_point *pt = gb_sweep_result_point(r, j);
            assert_int_equal(pt->index % 3, i);
            /* the same numbers as the whole run, bit for bit */
            assert_memory_equal(&pt->result, &gb_sweep_result_point(serial, pt->index)->result,
                                sizeof pt->result);
        }
        held += gb_sweep_result_count(r);
        snprintf(part[i], sizeof part[i], "%s/part%zu", dir, i + 1);
        assert_int_equal(gb_sweep_write(r, part[i]), GB_OK);
        gb_sweep_result_destroy(r);
        parts[i] = gb_sweep_result_read(part[i]);
        assert_non_null(parts[i]);
    }
    assert_int_equal(held, 6);
    /* in any order */
    const gb_sweep_result *order[3] = {parts[2], parts[0], parts[1]};
    gb_sweep_result *m = gb_sweep_merge(order, 3);
    assert_non_null(m);
    size_t sh, shs;
    gb_sweep_result_shard(m, &sh, &shs);
    assert_true(sh == 1 && shs == 1);
    assert_int_equal(gb_sweep_write(m, merged), GB_OK);
    static const char *const files[3] = {"sweep.json", "sweep.csv", "sweep.html"};
    for (int f = 0; f < 3; f++) {
        char x[4200], y[4200];
        snprintf(x, sizeof x, "%s/%s", whole, files[f]);
        snprintf(y, sizeof y, "%s/%s", merged, files[f]);
        assert_same_file(x, y);
    }
    b = dump(m);
    assert_string_equal(a, b);
    free(b);
    gb_sweep_result_destroy(m);

    /* refusals: a missing part, an overlap, a part of another grid */
    const gb_sweep_result *two[2] = {parts[0], parts[1]};
    assert_null(gb_sweep_merge(two, 2));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "missing"));
    const gb_sweep_result *dup[4] = {parts[0], parts[1], parts[2], parts[1]};
    assert_null(gb_sweep_merge(dup, 4));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "overlap"));
    gb_params p;
    shipped(&p);
    p.beta_s = 1e-4;
    gb_sweep *other = gb_sweep_create(&p);
    assert_int_equal(gb_sweep_add_axis(other, "friction.mu=0,0.05"), GB_OK);
    assert_int_equal(gb_sweep_add_axis(other, "operation.gear_torque_Nm=4,8,12"), GB_OK);
    o.shard = 2;
    o.shards = 3;
    gb_sweep_result *foreign = NULL;
    assert_int_equal(gb_sweep_run(other, &o, &foreign, NULL, NULL), GB_OK);
    const gb_sweep_result *mixed[3] = {parts[0], foreign, parts[2]};
    assert_null(gb_sweep_merge(mixed, 3));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "damping.beta_s"));
    assert_null(gb_sweep_merge(NULL, 0));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    gb_sweep_result_destroy(foreign);
    gb_sweep_destroy(other);
    for (int i = 0; i < 3; i++)
        gb_sweep_result_destroy(parts[i]);

    /* bad options and cancellation */
    gb_sweep_result *r = NULL;
    o.shard = 0;
    o.shards = 2;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_EINVAL);
    o.shard = 3;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_EINVAL);
    assert_null(r);
    gb_sweep_options_init(&o);
    o.jobs = -1;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_EINVAL);
    o.jobs = 1;
    o.analysis.samples_per_rev = 1001;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_EINVAL);
    o.analysis.samples_per_rev = 1024;
    assert_int_equal(gb_sweep_run(s, &o, &r, cancel_at_half, NULL), GB_ECANCELLED);
    assert_non_null(strstr(gb_error_message(), "cancelled"));
    assert_null(r);

    /* unwritable output: a file where the folder should be */
    char blocker[4200];
    snprintf(blocker, sizeof blocker, "%s/whole/sweep.json/sub", dir);
    assert_int_equal(gb_sweep_write(serial, blocker), GB_ECANTCREAT);
    gb_test_rmtree(dir);
    free(dir);
    free(a);
    gb_sweep_result_destroy(serial);
    gb_sweep_result_destroy(parallel);
    gb_sweep_destroy(s);
}

/* A point that fails stays in the result with its error; the others are computed. */
static void test_failed_point_kept(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    gb_sweep *s = gb_sweep_create(&p);
    /* rk4 at the paper's beta = 5e-4 s is refused (docs/model.md): GB_EUNSTABLE */
    assert_int_equal(gb_sweep_add_axis(s, "simulation.integrator=cvode,rk4"), GB_OK);
    gb_sweep_options o;
    gb_sweep_options_init(&o);
    o.jobs = 2;
    gb_sweep_result *r = NULL;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_OK);
    assert_int_equal(gb_sweep_result_point(r, 0)->status, GB_OK);
    assert_int_equal(gb_sweep_result_point(r, 1)->status, GB_EUNSTABLE);
    assert_true(strlen(gb_sweep_result_point(r, 1)->message) > 0);
    assert_int_equal(gb_sweep_result_status(r), GB_EUNSTABLE);
    assert_non_null(strstr(gb_error_message(), "simulation.integrator=rk4"));
    /* JSON round trip keeps the failure and every number */
    json_t *doc = gb_sweep_result_json(r);
    json_t *pt1 = json_array_get(json_object_get(doc, "points"), 1);
    assert_string_equal(json_string_value(json_object_get(pt1, "status")), "error");
    assert_int_equal(json_integer_value(json_object_get(pt1, "code")), GB_EUNSTABLE);
    json_t *pt0 = json_array_get(json_object_get(doc, "points"), 0);
    assert_string_equal(json_string_value(json_object_get(json_object_get(pt0, "values"),
                                                          "simulation.integrator")), "cvode");
    gb_sweep_result *back = gb_sweep_result_from_json(doc);
    assert_non_null(back);
    char *x = dump(r), *y = dump(back);
    assert_string_equal(x, y);
    free(x);
    free(y);
    assert_int_equal(gb_sweep_result_point(back, 1)->status, GB_EUNSTABLE);
    /* the page renders with a failed point (a gap and a warning) */
    char *dir = gb_test_tmpdir();
    assert_int_equal(gb_sweep_write(back, dir), GB_OK);
    size_t n;
    char *html = slurp(gb_test_path(dir, "sweep.html"), &n);
    assert_non_null(strstr(html, "failed"));
    assert_non_null(strstr(html, "<svg"));
    free(html);
    gb_test_rmtree(dir);
    free(dir);
    json_decref(doc);
    gb_sweep_result_destroy(back);
    gb_sweep_result_destroy(r);
    gb_sweep_destroy(s);
}

/* Reading: missing, malformed, foreign or inconsistent documents are GB_ENOINPUT /
 * GB_EDATA, never a crash. */
static void test_read_failures(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    assert_null(gb_sweep_result_read(gb_test_path(dir, "nothing")));
    assert_int_equal(gb_error_code(), GB_ENOINPUT);
    FILE *f = fopen(gb_test_path(dir, "sweep.json"), "w");
    fputs("{\"format\": \"gearbench-sweep\", \"schema_version\": 1, ", f); /* truncated */
    fclose(f);
    assert_null(gb_sweep_result_read(dir));
    assert_int_equal(gb_error_code(), GB_EDATA);

    json_t *doc = json_pack("{s:s}", "format", "something-else");
    assert_null(gb_sweep_result_from_json(doc));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(doc);

    /* a real document, then broken in several ways */
    gb_params p;
    shipped(&p);
    gb_sweep *s = gb_sweep_create(&p);
    assert_int_equal(gb_sweep_add_axis(s, "friction.mu=0.05"), GB_OK);
    gb_sweep_options o;
    gb_sweep_options_init(&o);
    gb_sweep_result *r = NULL;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_OK);
    doc = gb_sweep_result_json(r);
    json_t *copy = json_deep_copy(doc);
    json_object_set_new(copy, "schema_version", json_integer(2));
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(copy);
    copy = json_deep_copy(doc);
    json_object_set_new(json_object_get(copy, "base"), "friction.mu", json_string("oops"));
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(copy);
    copy = json_deep_copy(doc);
    json_object_set_new(json_array_get(json_object_get(copy, "points"), 0), "index",
                        json_integer(7));
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(copy);
    copy = json_deep_copy(doc);
    json_object_del(json_array_get(json_object_get(copy, "points"), 0), "contributions");
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(copy);
    copy = json_deep_copy(doc);
    json_object_set_new(json_object_get(copy, "shard"), "index", json_integer(3));
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(copy);
    gb_sweep_result *back = gb_sweep_result_from_json(doc);
    assert_non_null(back);
    gb_sweep_result_destroy(back);
    json_decref(doc);
    gb_sweep_result_destroy(r);
    gb_sweep_destroy(s);
    gb_test_rmtree(dir);
    free(dir);
}

/* A sampled design (docs/uncertainty.md): its points are the sampler's (recomputed here
 * from gb_lhs and the quantiles), applied to the parameters; it refuses axes and a grid
 * refuses factors; the uncertainty needs the whole design; the JSON round-trips and a
 * tampered value or seed is refused; designs of different seeds do not merge. */
static void test_sampled_design(void **state)
{
    (void)state;
    gb_params p;
    shipped(&p);
    gb_sweep *s = gb_sweep_create_sampled(&p, GB_SWEEP_LHS, 6, 9);
    assert_non_null(s);
    assert_int_equal(gb_sweep_add_factor(s, "friction.mu=uniform:0.03:0.07"), GB_OK);
    assert_int_equal(gb_sweep_add_factor(s, " operation.gear_torque_Nm = normal:8:0.5"), GB_OK);
    assert_int_equal(gb_sweep_add_axis(s, "damping.beta_s=1e-5"), GB_EINVAL);
    assert_int_equal(gb_sweep_point_count(s), 6);
    assert_int_equal(gb_sweep_param_count(s), 2);
    assert_int_equal(gb_sweep_axis_count(s), 0);
    assert_string_equal(gb_sweep_param_key(s, 1), "operation.gear_torque_Nm");
    double u[12];
    assert_int_equal(gb_lhs(6, 2, 9, u), GB_OK);
    for (size_t k = 0; k < 6; k++) {
        double mu = 0.03 + u[k * 2] * (0.07 - 0.03), T = 8 + 0.5 * gb_normal_quantile(u[k * 2 + 1]);
        assert_true(gb_sweep_point_value(s, k, 0) == mu);
        assert_close(gb_sweep_point_value(s, k, 1), T, 1e-15, 0);
        gb_params q;
        assert_int_equal(gb_sweep_point_params(s, k, &q), GB_OK);
        assert_true(q.mu == gb_sweep_point_value(s, k, 0));
        assert_true(q.gear_torque_Nm == gb_sweep_point_value(s, k, 1));
        char text[64];
        assert_int_equal(gb_sweep_point_value_text(s, k, 0, text, sizeof text), GB_OK);
        assert_true(strtod(text, NULL) == mu);
    }
    assert_true(isnan(gb_sweep_point_value(s, 6, 0)));
    gb_sweep *grid = gb_sweep_create(&p);
    assert_int_equal(gb_sweep_add_factor(grid, "friction.mu=uniform:0.03:0.07"), GB_EINVAL);
    assert_null(gb_sweep_create_sampled(&p, GB_SWEEP_LHS, 3, 1));
    assert_int_equal(gb_error_code(), GB_EINVAL);
    assert_null(gb_sweep_create_sampled(&p, GB_SWEEP_GRID, 8, 1));

    /* shard 1/2, then the whole */
    gb_sweep_options o;
    gb_sweep_options_init(&o);
    o.shard = 1;
    o.shards = 2;
    gb_sweep_result *half = NULL, *r = NULL;
    assert_int_equal(gb_sweep_run(s, &o, &half, NULL, NULL), GB_OK);
    gb_sweep_uncertainty *unc = malloc(sizeof *unc);
    assert_int_equal(gb_sweep_uncertainty_compute(half, unc), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "merge the shards first"));
    o.shard = o.shards = 1;
    assert_int_equal(gb_sweep_run(s, &o, &r, NULL, NULL), GB_OK);
    assert_int_equal(gb_sweep_uncertainty_compute(r, unc), GB_OK);
    assert_int_equal(unc->points, 6);
    assert_int_equal(unc->sobol, 0);
    assert_int_equal(unc->q[7].band.n, 6);
    assert_true(unc->q[7].band.p5 <= unc->q[7].band.p50 && unc->q[7].band.p50 <= unc->q[7].band.p95);
    free(unc);

    json_t *doc = gb_sweep_result_json(r);
    assert_non_null(json_object_get(doc, "uncertainty"));
    gb_sweep_result *back = gb_sweep_result_from_json(doc);
    assert_non_null(back);
    char *x = dump(r), *y = dump(back);
    assert_string_equal(x, y);
    free(x);
    free(y);
    json_t *copy = json_deep_copy(doc);
    json_t *v0 = json_object_get(json_array_get(json_object_get(copy, "points"), 2), "values");
    json_object_set_new(v0, "friction.mu", json_real(json_number_value(json_object_get(v0, "friction.mu")) * (1 + 1e-15)));
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "the design (seed 9)"));
    json_decref(copy);
    copy = json_deep_copy(doc);
    json_object_set_new(json_object_get(copy, "design"), "seed", json_integer(10));
    assert_null(gb_sweep_result_from_json(copy));
    assert_int_equal(gb_error_code(), GB_EDATA);
    json_decref(copy);

    /* another seed's shard does not merge with this one's */
    gb_sweep *s2 = gb_sweep_create_sampled(&p, GB_SWEEP_LHS, 6, 10);
    assert_int_equal(gb_sweep_add_factor(s2, "friction.mu=uniform:0.03:0.07"), GB_OK);
    assert_int_equal(gb_sweep_add_factor(s2, "operation.gear_torque_Nm=normal:8:0.5"), GB_OK);
    gb_sweep_result *other = NULL;
    o.shard = 2;
    o.shards = 2;
    assert_int_equal(gb_sweep_run(s2, &o, &other, NULL, NULL), GB_OK);
    const gb_sweep_result *parts[2] = {half, other};
    assert_null(gb_sweep_merge(parts, 2));
    assert_int_equal(gb_error_code(), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "another design"));

    json_decref(doc);
    gb_sweep_result_destroy(other);
    gb_sweep_result_destroy(back);
    gb_sweep_result_destroy(half);
    gb_sweep_result_destroy(r);
    gb_sweep_destroy(s2);
    gb_sweep_destroy(grid);
    gb_sweep_destroy(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_order),
        cmocka_unit_test(test_axis_errors),
        cmocka_unit_test(test_shards_partition),
        cmocka_unit_test(test_run_parallel_shards_merge),
        cmocka_unit_test(test_failed_point_kept),
        cmocka_unit_test(test_read_failures),
        cmocka_unit_test(test_sampled_design),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
