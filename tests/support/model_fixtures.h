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

#endif
