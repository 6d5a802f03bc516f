/* Fixtures of the model tests (model_fixtures.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "model_fixtures.h"
#include "test_support.h"

#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "gearbench/model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int gb_test_write_harmonic_surface(const char *path)
{
    double P[24], D[5], K[120];
    for (int i = 0; i < 24; i++)
        P[i] = i / 24.0;
    for (int j = 0; j < 5; j++)
        D[j] = (j + 1) * 1e-6;
    for (int i = 0; i < 24; i++)
        for (int j = 0; j < 5; j++)
            K[i * 5 + j] = 1.5e8 * (1 + 0.15 * cos(2 * M_PI * P[i]) + 0.05 * sin(6 * M_PI * P[i])) *
                           (1 + 0.1 * j);
    gb_mesh_surface *s = gb_mesh_surface_create(P, 24, D, 5, K);
    if (s == NULL)
        return gb_error_code();
    int rc = gb_mesh_surface_write(s, path);
    gb_mesh_surface_destroy(s);
    return rc;
}

static char *surface_dir;
static char surface_file[4096];

int gb_test_harmonic_surface_setup(void **state)
{
    (void)state;
    surface_dir = gb_test_tmpdir();
    if (surface_dir == NULL)
        return 1;
    snprintf(surface_file, sizeof surface_file, "%s", gb_test_path(surface_dir, "surface.csv"));
    return gb_test_write_harmonic_surface(surface_file) != GB_OK;
}

int gb_test_harmonic_surface_teardown(void **state)
{
    (void)state;
    gb_test_rmtree(surface_dir);
    free(surface_dir);
    surface_dir = NULL;
    return 0;
}

const char *gb_test_harmonic_surface_path(void)
{
    return surface_file;
}

void gb_test_write_validation_surface(const char *path)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "pitch_fraction,delta_m,stiffness_N_per_m\n");
    for (int i = 0; i < 24; i++) {
        double p = i / 24.0;
        for (int j = 1; j <= 10; j++) {
            double d = j * 1e-6;
            double k = 2e8 * (1 + 0.15 * cos(2 * M_PI * p) + 0.05 * cos(4 * M_PI * p + 1)) *
                       (1 + 0.02 * j);
            fprintf(f, "%.17g,%.17g,%.17g\n", p, d, k);
        }
    }
    assert_int_equal(fclose(f), 0);
}

void gb_test_write_params(const struct gb_params *p, const char *path)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    char section[64] = "", buf[5000];
    for (size_t i = 0; i < gb_params_key_count(); i++) {
        const char *key = gb_params_key_name(i);
        const char *dot = strchr(key, '.');
        assert_non_null(dot);
        if (strncmp(section, key, (size_t)(dot - key)) != 0 || section[dot - key] != '\0') {
            snprintf(section, sizeof section, "%.*s", (int)(dot - key), key);
            fprintf(f, "[%s]\n", section);
        }
        assert_int_equal(gb_params_format(p, key, buf, sizeof buf), GB_OK);
        if (buf[0] != '\0')
            fprintf(f, "%s = %s\n", dot + 1, buf);
    }
    assert_int_equal(fclose(f), 0);
}
