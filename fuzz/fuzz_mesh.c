/* libFuzzer harness for the mesh stiffness files (docs/mesh.md): the input bytes become
 * a file read as a surface (gb_mesh_surface_load) and as an FE result
 * (gb_mesh_surface_from_fe with the paper's geometry, 12 x 4 output points), through
 * the strict CSV reader of src/model/mesh_csv.c. A surface that loads is evaluated
 * over the pitch and beyond both ends of its compression range: every value must be
 * finite and >= 0. Any result is fine except a crash, a leak, a hang or a failure
 * without code and message. Built only with clang and -DGB_FUZZ=ON; seeds in
 * fuzz/corpus/mesh/, crashes kept in fuzz/regressions/mesh/ (docs/fuzzing.md). */
#include "gearbench/error.h"
#include "gearbench/mesh.h"
#include "fuzz_common.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

static void check_surface(const gb_mesh_surface *s)
{
    size_t np, nd;
    const double *p, *d, *k;
    gb_mesh_surface_grid(s, &np, &nd, &p, &d, &k);
    for (int i = 0; i <= 16; i++)
        for (int j = -1; j <= 5; j++) {
            double delta = d[0] + (d[nd - 1] - d[0]) * j / 4.0;
            double dp, dd, v = gb_mesh_surface_eval(s, i / 16.0, delta, &dp, &dd);
            if (!isfinite(v) || v < 0.0 || !isfinite(dp) || !isfinite(dd))
                abort();
        }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size);
    if (path == NULL)
        return 0;
    gb_mesh_surface *s = gb_mesh_surface_load(path);
    if (s != NULL) {
        check_surface(s);
        gb_mesh_surface_destroy(s);
    } else {
        fuzz_check_failure();
    }
    const gb_fe_geometry g = {
        .pressure_angle_rad = 20.0 * M_PI / 180.0,
        .lead_angle_rad = atan(1.0 * 45.2 / (30.0 * 16.0)),
        .worm_radius_m = 0.016, .gear_radius_m = 0.0452,
        .r_fe_worm_m = 1.0e-4, .r_fe_gear_m = 3.5e-4,
    };
    s = gb_mesh_surface_from_fe(path, &g, 12, 4);
    if (s != NULL) {
        check_surface(s);
        gb_mesh_surface_destroy(s);
    } else {
        fuzz_check_failure();
    }
    gb_error_clear();
    return 0;
}
