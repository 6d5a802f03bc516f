/* tests/support — fixtures of the model tests. Include after test_support.h. */
#ifndef GB_TEST_MODEL_FIXTURES_H
#define GB_TEST_MODEL_FIXTURES_H

/* Writes the model tests' mesh stiffness surface to `path` (surface CSV): 24 pitch
 * cells with a 15 % first and a 5 % third pitch harmonic around 1.5e8 N/m, hardening by
 * 10 % per um over delta = 1..5 um. GB_OK or the writer's error code. */
int gb_test_write_harmonic_surface(const char *path);

/* cmocka group set-up and tear-down: that surface written into a fresh temporary
 * folder, removed at the end; gb_test_harmonic_surface_path() is its file. */
int gb_test_harmonic_surface_setup(void **state);
int gb_test_harmonic_surface_teardown(void **state);
const char *gb_test_harmonic_surface_path(void);

/* Writes the validation tests' mesh stiffness surface to `path` (CSV, asserting on
 * failure): 24 pitch cells with a 15 % first and a 5 % second pitch harmonic (phase 1
 * rad) around 2e8 N/m, hardening by 2 % per um over delta = 1..10 um. */
void gb_test_write_validation_surface(const char *path);

/* Writes every key of `p` that has a value as a parameter file at `path` (sections in
 * the order of gb_params_key_name; asserts on failure), so that gb_params_load of it
 * gives p back. */
struct gb_params;
void gb_test_write_params(const struct gb_params *p, const char *path);

#endif
