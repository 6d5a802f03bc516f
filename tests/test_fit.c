/* The calibration's contract (docs/fit.md, gearbench/fit.h) without running a fit: the
 * --free spec parser (KEY, KEY=LO:HI, and every malformed form refused with GB_EINVAL),
 * the options' defaults (periodic records on), and gb_fit_run's refusals before any work
 * (no free parameter, an unknown key, a choice key, a key twice, LO >= HI, bounds outside
 * the key's range, a start outside its bounds, bad options), each naming what is wrong;
 * destroy(NULL). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"

#include "gearbench/error.h"
#include "gearbench/fit.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void test_parse(void **state)
{
    (void)state;
    gb_fit_free f;
    assert_int_equal(gb_fit_free_parse("inertia.worm_mass_kg", &f), GB_OK);
    assert_string_equal(f.key, "inertia.worm_mass_kg");
    assert_true(isnan(f.lo) && isnan(f.hi));
    assert_int_equal(gb_fit_free_parse("friction.mu=0.01:0.2", &f), GB_OK);
    assert_string_equal(f.key, "friction.mu");
    assert_true(f.lo == 0.01 && f.hi == 0.2);
    assert_int_equal(gb_fit_free_parse("damping.alpha_per_s=-1:3e2", &f), GB_OK);
    assert_true(f.lo == -1 && f.hi == 300);
    static const char *const bad[] = {"", "=1:2", "friction.mu=", "friction.mu=1", "friction.mu=a:2",
                                      "friction.mu=1:b", "friction.mu=1:2x", "friction.mu=0.2:0.1",
                                      "friction.mu=0.1:0.1", "friction.mu=inf:1", "friction.mu=0:nan"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(gb_fit_free_parse(bad[i], &f), GB_EINVAL);
        assert_non_null(strstr(gb_error_message(), "--free"));
    }
    assert_int_equal(gb_fit_free_parse("friction.mu=0.2:0.1", &f), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "must be below HI"));
    assert_int_equal(gb_fit_free_parse(NULL, &f), GB_EINVAL);
}

static void test_options(void **state)
{
    (void)state;
    gb_fit_options o;
    gb_fit_options_init(&o);
    assert_int_equal(o.max_iter, 25);
    assert_true(o.use_te && o.use_shapes && o.use_trends);
    assert_true(o.fd_step == 1e-3 && o.xtol == 1e-6);
    assert_int_equal(o.max_order, GB_RESULTS_MAX_ORDER);
    assert_int_equal(o.periodic, 1);   /* periodic records (docs/fit.md) */
    gb_fit_result_destroy(NULL);
}

static gb_campaign *shipped(void)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/datasets/campaign/campaign.ini", gb_test_source_dir());
    gb_campaign *c = gb_campaign_load(path);
    assert_non_null(c);
    return c;
}

/* gb_fit_run with one spec refuses with GB_EINVAL and a message holding `want` */
static void refused(gb_campaign *c, const char *spec, const char *want)
{
    gb_fit_free f;
    assert_int_equal(gb_fit_free_parse(spec, &f), GB_OK);
    gb_fit_result *r = (gb_fit_result *)1;
    assert_int_equal(gb_fit_run(c, &f, 1, NULL, &r), GB_EINVAL);
    assert_null(r);
    if (strstr(gb_error_message(), want) == NULL)
        fail_msg("'%s': message '%s' lacks '%s'", spec, gb_error_message(), want);
}

static void test_refusals(void **state)
{
    (void)state;
    gb_campaign *c = shipped();
    refused(c, "inertia.worm_mas_kg", "unknown parameter");
    refused(c, "friction.normal_force", "not a numeric parameter");
    refused(c, "stiffness.mesh_surface", "not a numeric parameter");
    refused(c, "friction.mu=0.01:2", "physical range");
    refused(c, "friction.mu=0.06:0.1", "is not inside its bounds");
    refused(c, "friction.mu=0.01:0.05", "is not inside its bounds");   /* on a bound */
    refused(c, "operation.speed_ripple_pct", "not positive");         /* 0: no default bounds */
    gb_fit_free two[2];
    assert_int_equal(gb_fit_free_parse("friction.mu", &two[0]), GB_OK);
    assert_int_equal(gb_fit_free_parse("friction.mu", &two[1]), GB_OK);
    gb_fit_result *r = NULL;
    assert_int_equal(gb_fit_run(c, two, 2, NULL, &r), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "given twice"));
    assert_int_equal(gb_fit_run(c, two, 0, NULL, &r), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "no free parameter"));
    gb_fit_options o;
    gb_fit_options_init(&o);
    o.max_iter = 0;
    assert_int_equal(gb_fit_run(c, two, 1, &o, &r), GB_EINVAL);
    gb_fit_options_init(&o);
    o.use_te = o.use_shapes = o.use_trends = 0;
    assert_int_equal(gb_fit_run(c, two, 1, &o, &r), GB_EINVAL);
    assert_int_equal(gb_fit_run(NULL, two, 1, NULL, &r), GB_EINVAL);
    assert_null(r);
    gb_campaign_destroy(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse),
        cmocka_unit_test(test_options),
        cmocka_unit_test(test_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
