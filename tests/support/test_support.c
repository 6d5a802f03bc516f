/* Shared test helpers: see test_support.h. */
#define _XOPEN_SOURCE 700
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"

#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void gb_assert_close_impl(double a, double b, double abs_tol, double rel_tol,
                          const char *sa, const char *sb, const char *file, int line)
{
    double tol = abs_tol + rel_tol * fabs(b);
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.17g is not close to %s = %.17g (|diff| %.3g > tol %.3g)\n",
                    sa, a, sb, b, fabs(a - b), tol);
        _fail(file, line);
    }
}

char *gb_test_tmpdir(void)
{
    const char *base = getenv("TMPDIR");
    char buf[4096];
    snprintf(buf, sizeof buf, "%s/gbtest.XXXXXX", base && base[0] ? base : "/tmp");
    if (mkdtemp(buf) == NULL)
        return NULL;
    return strdup(buf);
}

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st; (void)flag; (void)ftw;
    return remove(path);
}

void gb_test_rmtree(const char *path)
{
    if (path != NULL)
        nftw(path, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

const char *gb_test_path(const char *dir, const char *name)
{
    static char slots[8][4096];
    static int next;
    char *p = slots[next++ & 7];
    snprintf(p, 4096, "%s/%s", dir, name);
    return p;
}

const char *gb_test_source_dir(void)
{
    const char *s = getenv("GB_SOURCE_DIR");
    return s && s[0] ? s : GB_SOURCE_DIR;
}

void gb_test_rng_seed(gb_test_rng *r, unsigned long long seed)
{
    r->s = seed ? seed : 0x9E3779B97F4A7C15ULL;
}

double gb_test_rng_uniform(gb_test_rng *r)
{
    unsigned long long x = r->s;
    x ^= x << 13; x ^= x >> 7; x ^= x << 17;
    r->s = x;
    return (double)(x >> 11) * (1.0 / 9007199254740992.0);
}

double gb_test_rng_normal(gb_test_rng *r)
{
    double u1 = gb_test_rng_uniform(r), u2 = gb_test_rng_uniform(r);
    if (u1 < 1e-300) u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(2.0 * M_PI * u2);
}
