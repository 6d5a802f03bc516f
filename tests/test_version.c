/* gb_version and the generated gearbench/version.h: the library linked reports the
 * version the headers were generated with, which is the CMake project version, and the
 * macros agree with the string. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "gearbench/version.h"

#include <stdio.h>
#include <string.h>

static void library_reports_the_header_version(void **state)
{
    (void)state;
    assert_non_null(gb_version());
    assert_string_equal(gb_version(), GB_VERSION_STRING);
    /* GB_VERSION: the project version CMake passes to every target */
    assert_string_equal(gb_version(), GB_VERSION);
}

static void macros_spell_the_string(void **state)
{
    (void)state;
    char s[64];
    snprintf(s, sizeof s, "%d.%d.%d", GB_VERSION_MAJOR, GB_VERSION_MINOR, GB_VERSION_PATCH);
    assert_string_equal(s, GB_VERSION_STRING);
    assert_int_equal(GB_VERSION_NUMBER,
                     GB_VERSION_MAJOR * 10000 + GB_VERSION_MINOR * 100 + GB_VERSION_PATCH);
#if !defined(GB_VERSION_NUMBER) || GB_VERSION_NUMBER < 0
    fail_msg("GB_VERSION_NUMBER is not usable in #if");
#endif
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(library_reports_the_header_version),
        cmocka_unit_test(macros_spell_the_string),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
