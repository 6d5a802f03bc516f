/* gb_data_dir, gb_data_path (gearbench/data.h): the shipped data found at run time. In
 * the build tree the test executables sit in build/, where the build links datasets/ as
 * share/gearbench, so the relative rule finds the source tree's datasets/ (canonical);
 * $GEARBENCH_DATA_DIR overrides it and, when wrong, is an error naming it; bad arguments
 * and short buffers are refused. The relocated install is tests/install/test_install.sh. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/data.h"
#include "gearbench/error.h"
#include "gearbench/model.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char *tmp;
static char datasets[PATH_MAX];   /* realpath of the source tree's datasets/ */

static int setup(void **state)
{
    (void)state;
    unsetenv("GEARBENCH_DATA_DIR");
    unsetenv("GEARBENCH_PARAMS");
    char p[PATH_MAX];
    snprintf(p, sizeof p, "%s/datasets", gb_test_source_dir());
    if (realpath(p, datasets) == NULL)
        return 1;
    tmp = gb_test_tmpdir();
    return tmp == NULL;
}

static int teardown(void **state)
{
    (void)state;
    gb_test_rmtree(tmp);
    free(tmp);
    return 0;
}

static void build_tree_finds_the_shipped_data(void **state)
{
    (void)state;
    char buf[PATH_MAX], expect[PATH_MAX + 32];
    assert_int_equal(gb_data_dir(buf, sizeof buf), GB_OK);
    assert_string_equal(buf, datasets);
    assert_int_equal(gb_data_path("worm-gear.ini", buf, sizeof buf), GB_OK);
    snprintf(expect, sizeof expect, "%s/worm-gear.ini", datasets);
    assert_string_equal(buf, expect);
    assert_int_equal(gb_data_path("campaign/campaign.ini", buf, sizeof buf), GB_OK);
    snprintf(expect, sizeof expect, "%s/campaign/campaign.ini", datasets);
    assert_string_equal(buf, expect);
    /* the default parameter file is the shipped one */
    assert_int_equal(gb_params_default_path(buf, sizeof buf), GB_OK);
    snprintf(expect, sizeof expect, "%s/worm-gear.ini", datasets);
    assert_string_equal(buf, expect);
    /* an empty variable counts as unset */
    setenv("GEARBENCH_DATA_DIR", "", 1);
    assert_int_equal(gb_data_dir(buf, sizeof buf), GB_OK);
    assert_string_equal(buf, datasets);
    unsetenv("GEARBENCH_DATA_DIR");
}

static void a_file_not_shipped_names_every_folder_tried(void **state)
{
    (void)state;
    char buf[PATH_MAX];
    assert_int_equal(gb_data_path("no-such-file.ini", buf, sizeof buf), GB_ENOINPUT);
    const char *m = gb_error_message();
    assert_non_null(strstr(m, "cannot find 'no-such-file.ini' in the gearbench data folders (tried '"));
    assert_non_null(strstr(m, "/share/gearbench'"));           /* beside the executable */
    assert_non_null(strstr(m, "); set GEARBENCH_DATA_DIR"));
}

static void environment_overrides_and_is_the_only_candidate(void **state)
{
    (void)state;
    char real[PATH_MAX], buf[PATH_MAX], expect[PATH_MAX + 64];
    assert_non_null(realpath(tmp, real));
    FILE *f = fopen(gb_test_path(tmp, "mine.ini"), "w");
    assert_non_null(f);
    fputs("[friction]\nmu = 0.02\n", f);
    fclose(f);
    setenv("GEARBENCH_DATA_DIR", tmp, 1);
    assert_int_equal(gb_data_dir(buf, sizeof buf), GB_OK);
    assert_string_equal(buf, real);
    assert_int_equal(gb_data_path("mine.ini", buf, sizeof buf), GB_OK);
    snprintf(expect, sizeof expect, "%s/mine.ini", real);
    assert_string_equal(buf, expect);
    /* the shipped file is not there: an error naming the variable, no fallback */
    assert_int_equal(gb_data_path("worm-gear.ini", buf, sizeof buf), GB_ENOINPUT);
    snprintf(expect, sizeof expect,
             "cannot open '%s/worm-gear.ini' (GEARBENCH_DATA_DIR): No such file or directory", tmp);
    assert_string_equal(gb_error_message(), expect);
    assert_int_equal(gb_params_default_path(buf, sizeof buf), GB_ENOINPUT);
    char full[PATH_MAX + 256];
    snprintf(full, sizeof full, "cannot find the default parameter file (use --params FILE or "
                                "set GEARBENCH_PARAMS): %s", expect);
    assert_string_equal(gb_error_message(), full);
    /* GEARBENCH_PARAMS still comes first */
    setenv("GEARBENCH_PARAMS", gb_test_path(tmp, "mine.ini"), 1);
    assert_int_equal(gb_params_default_path(buf, sizeof buf), GB_OK);
    assert_string_equal(buf, gb_test_path(tmp, "mine.ini"));
    unsetenv("GEARBENCH_PARAMS");
    unsetenv("GEARBENCH_DATA_DIR");
}

static void environment_naming_no_folder_is_an_error(void **state)
{
    (void)state;
    char buf[PATH_MAX], expect[PATH_MAX + 128];
    const char *missing = gb_test_path(tmp, "absent");
    setenv("GEARBENCH_DATA_DIR", missing, 1);
    assert_int_equal(gb_data_dir(buf, sizeof buf), GB_ENOINPUT);
    snprintf(expect, sizeof expect, "GEARBENCH_DATA_DIR '%s' is not a folder: No such file or "
                                    "directory", missing);
    assert_string_equal(gb_error_message(), expect);
    const char *file = gb_test_path(tmp, "plain");
    FILE *f = fopen(file, "w");
    assert_non_null(f);
    fclose(f);
    setenv("GEARBENCH_DATA_DIR", file, 1);
    assert_int_equal(gb_data_dir(buf, sizeof buf), GB_ENOINPUT);
    snprintf(expect, sizeof expect, "GEARBENCH_DATA_DIR '%s' is not a folder: Not a directory",
             file);
    assert_string_equal(gb_error_message(), expect);
    unsetenv("GEARBENCH_DATA_DIR");
}

static void bad_arguments_and_short_buffers(void **state)
{
    (void)state;
    char buf[PATH_MAX];
    assert_int_equal(gb_data_path(NULL, buf, sizeof buf), GB_EINVAL);
    assert_int_equal(gb_data_path("", buf, sizeof buf), GB_EINVAL);
    assert_int_equal(gb_data_path("/etc/passwd", buf, sizeof buf), GB_EINVAL);
    assert_string_equal(gb_error_message(),
                        "gb_data_path: '/etc/passwd' is not a path relative to the data folder");
    assert_int_equal(gb_data_path("worm-gear.ini", NULL, 10), GB_EINVAL);
    assert_int_equal(gb_data_dir(NULL, 10), GB_EINVAL);
    /* one byte short of the path and its NUL */
    size_t need = strlen(datasets) + 1;
    assert_int_equal(gb_data_dir(buf, need - 1), GB_EINVAL);
    assert_non_null(strstr(gb_error_message(), "too small"));
    assert_int_equal(gb_data_dir(buf, need), GB_OK);
    assert_string_equal(buf, datasets);
    size_t need_ini = need + strlen("/worm-gear.ini");
    assert_int_equal(gb_data_path("worm-gear.ini", buf, need_ini - 1), GB_EINVAL);
    assert_int_equal(gb_data_path("worm-gear.ini", buf, need_ini), GB_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(build_tree_finds_the_shipped_data),
        cmocka_unit_test(a_file_not_shipped_names_every_folder_tried),
        cmocka_unit_test(environment_overrides_and_is_the_only_candidate),
        cmocka_unit_test(environment_naming_no_folder_is_an_error),
        cmocka_unit_test(bad_arguments_and_short_buffers),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
