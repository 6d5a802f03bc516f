/* Mesh stiffness from averaged FE displacements (paper section 3, Eqs. 19-21; SPEC
 * section 4 "Mesh stiffness from FE"): x_r per (pitch, torque), k_m = T / (R_w x_r),
 * resampled into a surface k_m(p, delta) (paper Fig. 12). */
#include "gearbench/mesh.h"

#include "gearbench/error.h"

gb_mesh_surface *gb_mesh_surface_from_fe(const char *csv_path, const gb_fe_geometry *g,
                                         size_t n_pitch, size_t n_delta)
{
    (void)csv_path; (void)g; (void)n_pitch; (void)n_delta;
    gb_error_set(GB_ENOTIMPL, "mesh stiffness from FE is not built yet");
    return NULL;
}
