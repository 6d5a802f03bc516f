/* Text that is not UTF-8 (docs/io.md "Text encodings"): the validity check against the
 * well-formed sequences of RFC 3629 (overlong forms, surrogates, code points above
 * U+10FFFF and cut sequences refused), stray bytes read as Latin-1 for JSON (the
 * expected bytes written out by hand from ISO 8859-1's table), JSON text and keys of a
 * channel named in Latin-1, and the INI readers' refusal of a line that is not UTF-8
 * (the parameter file and the campaign: exit 78 with the line and the column; whole-line
 * comments exempt). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "../src/common/utf8.h"
#include "gearbench/error.h"
#include "gearbench/model.h"
#include "gearbench/output.h"
#include "gearbench/validate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static size_t invalid_at(const char *s)
{
    return gb_utf8_invalid(s, strlen(s));
}

static void test_valid_sequences(void **state)
{
    (void)state;
    assert_int_equal(invalid_at(""), 0);
    assert_int_equal(invalid_at("acc_x m/s2"), 10);
    assert_int_equal(invalid_at("\xc2\xb0" "C"), 3);                  /* U+00B0 */
    assert_int_equal(invalid_at("\xe2\x82\xac"), 3);                  /* U+20AC */
    assert_int_equal(invalid_at("\xed\x9f\xbf"), 3);                  /* U+D7FF */
    assert_int_equal(invalid_at("\xf0\x9f\x94\xa7"), 4);              /* U+1F527 */
    assert_int_equal(invalid_at("\xf4\x8f\xbf\xbf"), 4);              /* U+10FFFF */
}

static void test_invalid_sequences(void **state)
{
    (void)state;
    assert_int_equal(invalid_at("acc_\xb0" "C"), 4);                  /* Latin-1 degree */
    assert_int_equal(invalid_at("ab\xc0\x80"), 2);                    /* overlong NUL */
    assert_int_equal(invalid_at("\xc1\xbf"), 0);                      /* overlong */
    assert_int_equal(invalid_at("\xe0\x9f\xbf"), 0);                  /* overlong 3-byte */
    assert_int_equal(invalid_at("x\xed\xa0\x80"), 1);                 /* surrogate D800 */
    assert_int_equal(invalid_at("\xf0\x8f\xbf\xbf"), 0);              /* overlong 4-byte */
    assert_int_equal(invalid_at("\xf4\x90\x80\x80"), 0);              /* above U+10FFFF */
    assert_int_equal(invalid_at("\xf5\x80\x80\x80"), 0);
    assert_int_equal(invalid_at("ok\xe2\x82"), 2);                    /* cut */
    assert_int_equal(invalid_at("\xe2\x28\xa1"), 0);                  /* bad continuation */
    assert_int_equal(invalid_at("\x80"), 0);                          /* lone continuation */
    assert_int_equal(invalid_at("\xff"), 0);
}

static void test_latin1_strays(void **state)
{
    (void)state;
    struct { const char *in, *out; } cases[] = {
        { "plain", "plain" },
        { "acc_\xb0" "C", "acc_\xc2\xb0" "C" },                       /* ° */
        { "\xe9t\xe9", "\xc3\xa9t\xc3\xa9" },                         /* été */
        { "\xc3\xa9\xe9", "\xc3\xa9\xc3\xa9" },                       /* UTF-8 é kept, stray é */
        { "\xff\x80", "\xc3\xbf\xc2\x80" },                           /* ÿ, U+0080 */
        { "\xe2\x82", "\xc3\xa2\xc2\x82" },                           /* a cut sequence */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *t = gb_utf8_from_latin1_strays(cases[i].in);
        assert_non_null(t);
        assert_string_equal(t, cases[i].out);
        assert_int_equal(invalid_at(t), strlen(t));
        free(t);
    }
}

static void test_json_text_and_keys(void **state)
{
    (void)state;
    json_t *o = json_object();
    assert_non_null(o);
    assert_int_equal(gb_json_set(o, "acc_\xb0" "C", gb_json_text("m/s\xb2")), 0);
    assert_int_equal(gb_json_set(o, "plain", gb_json_text("\xc2\xb0" "C")), 0);
    assert_int_equal(gb_json_set(o, "none", gb_json_text(NULL)), 0);
    char *s = json_dumps(o, JSON_PRESERVE_ORDER | JSON_COMPACT | JSON_ENSURE_ASCII);
    assert_non_null(s);
    assert_string_equal(s, "{\"acc_\\u00B0C\":\"m/s\\u00B2\",\"plain\":\"\\u00B0C\",\"none\":null}");
    free(s);
    json_decref(o);
}

static char *tmp;

static int setup(void **state)
{
    (void)state;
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

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_ini_refuses_latin1(void **state)
{
    (void)state;
    char path[4096];
    snprintf(path, sizeof path, "%s/params.ini", tmp);
    write_file(path, "[gearbox]\nmodule_mm = 3 ; r\xe9glage\n");
    gb_params p;
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, path), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "params.ini:2: not UTF-8 text (byte 0xE9 at column 18)"));
    gb_error_clear();
    /* a whole-line comment may hold any bytes (it never reaches a value); UTF-8 loads */
    write_file(path, "[gearbox]\n  # r\xe9glage du banc\n; \xb0\nmodule_mm = 3 ; r\xc3\xa9glage\n");
    gb_params_init(&p);
    assert_int_equal(gb_params_load(&p, path), GB_OK);
    assert_true(fabs(p.module_m - 3e-3) < 1e-15);

    snprintf(path, sizeof path, "%s/campaign.ini", tmp);
    write_file(path, "[campaign]\nname = banc \xb0" "1\n");
    gb_campaign *c = gb_campaign_load(path);
    assert_null(c);
    assert_int_equal(gb_error_code(), GB_ECONFIG);
    assert_non_null(strstr(gb_error_message(), "campaign.ini:2: not UTF-8 text (byte 0xB0 at column 13)"));
    gb_error_clear();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_valid_sequences),
        cmocka_unit_test(test_invalid_sequences),
        cmocka_unit_test(test_latin1_strays),
        cmocka_unit_test(test_json_text_and_keys),
        cmocka_unit_test_setup_teardown(test_ini_refuses_latin1, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
