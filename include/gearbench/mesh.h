/* gearbench/mesh.h — the mesh stiffness surface k_m(p, delta) (SPEC section 4) and its
 * derivation from averaged FE displacements (paper Eqs. 19-21).
 * p: fraction of the angular pitch, [0, 1), periodic; delta: mesh compression along
 * the line of action (m); k_m: secant stiffness (N/m), mesh force = k_m * delta. */
#ifndef GEARBENCH_MESH_H
#define GEARBENCH_MESH_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_mesh_surface gb_mesh_surface;

/* A surface on the rectangular grid p[np] (ascending, in [0, 1)) x delta[nd]
 * (ascending, > 0), values k[i * nd + j] at (p[i], delta[j]), all > 0 and finite.
 * np >= 1, nd >= 1 (np = nd = 1 is a constant). Arrays are copied. */
gb_mesh_surface *gb_mesh_surface_create(const double *p, size_t np, const double *delta,
                                        size_t nd, const double *k);
/* A constant stiffness k (N/m) with contact loss. */
gb_mesh_surface *gb_mesh_surface_constant(double k);
/* Load the long-form CSV `pitch_fraction,delta_m,stiffness_N_per_m` (any row order,
 * rectangular grid). GB_ENOINPUT if unreadable, GB_EDATA (with the line number) if
 * malformed, not rectangular, or holds a non-positive/non-finite value. */
gb_mesh_surface *gb_mesh_surface_load(const char *path);
/* Write it in the same long form, atomically. */
int gb_mesh_surface_write(const gb_mesh_surface *s, const char *path);
void gb_mesh_surface_destroy(gb_mesh_surface *s);

/* k_m at (p, delta): p wrapped into [0, 1) and interpolated periodically, delta
 * clamped to the grid's range, 0 for delta <= 0 (contact loss). C1 in both
 * arguments inside the grid (the integrator's Newton iteration relies on it).
 * Optional derivatives dk/dp and dk/ddelta (NULL to skip). Thread-safe. */
double gb_mesh_surface_eval(const gb_mesh_surface *s, double p, double delta,
                            double *dk_dp, double *dk_ddelta);

/* The grid (views owned by the surface). */
void gb_mesh_surface_grid(const gb_mesh_surface *s, size_t *np, size_t *nd,
                          const double **p, const double **delta, const double **k);

/* Geometry the FE reduction needs. */
typedef struct gb_fe_geometry {
    double pressure_angle_rad, lead_angle_rad;
    double worm_radius_m, gear_radius_m;     /* R_w, R_g */
    double r_fe_worm_m, r_fe_gear_m;         /* radii of the FE result nodes (Eq. 21) */
} gb_fe_geometry;

/* From a CSV of averaged nodal results, one row per (pitch fraction, worm torque):
 * `pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg` (m): theta_i = u_theta,i /
 * r_FE,i (Eq. 21), x_r by Eq. 20, k_m = T / (R_w x_r) (Eq. 19); then resampled on a
 * rectangular grid of n_pitch x n_delta points (the paper's Fig. 12). */
gb_mesh_surface *gb_mesh_surface_from_fe(const char *csv_path, const gb_fe_geometry *g,
                                         size_t n_pitch, size_t n_delta);

#ifdef __cplusplus
}
#endif
#endif
