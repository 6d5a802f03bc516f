/* Fixtures of the model tests (model_fixtures.h). */
#include "model_fixtures.h"

#include "gearbench/error.h"
#include "gearbench/mesh.h"

#include <math.h>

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
