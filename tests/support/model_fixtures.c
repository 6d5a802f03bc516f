/* Fixtures of the model tests (model_fixtures.h). */
#include "model_fixtures.h"
#include "test_support.h"

#include "gearbench/error.h"
#include "gearbench/mesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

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
