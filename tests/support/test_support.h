/* tests/support — shared by every cmocka test: a double-precision closeness assertion
 * (cmocka 1.1.5's assert_float_equal casts to float), temporary folders, and paths to
 * the source tree. Include after <setjmp.h>, <stdarg.h>, <stddef.h> and <cmocka.h>. */
#ifndef GB_TEST_SUPPORT_H
#define GB_TEST_SUPPORT_H

#include <stddef.h>

/* Fails the test unless |a - b| <= abs_tol + rel_tol * |b|; prints both values. */
#define assert_close(a, b, abs_tol, rel_tol) \
    gb_assert_close_impl((a), (b), (abs_tol), (rel_tol), #a, #b, __FILE__, __LINE__)
void gb_assert_close_impl(double a, double b, double abs_tol, double rel_tol,
                          const char *sa, const char *sb, const char *file, int line);

/* A fresh empty folder under $TMPDIR (or /tmp) for this test; removed with its
 * content by gb_test_rmtree. Returns a malloc'd path. */
char *gb_test_tmpdir(void);
void gb_test_rmtree(const char *path);
/* "<dir>/<name>" in a static rotating buffer (8 slots). */
const char *gb_test_path(const char *dir, const char *name);
/* The source tree ($GB_SOURCE_DIR, else the configure-time path). */
const char *gb_test_source_dir(void);

/* Deterministic normal deviates (xorshift + Box-Muller) for signal generators. */
typedef struct gb_test_rng { unsigned long long s; } gb_test_rng;
void gb_test_rng_seed(gb_test_rng *r, unsigned long long seed);
double gb_test_rng_uniform(gb_test_rng *r);   /* [0, 1) */
double gb_test_rng_normal(gb_test_rng *r);    /* N(0, 1) */

#endif
