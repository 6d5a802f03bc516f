/* gearbench/mesh.h — the mesh stiffness surface k_m(p, delta) (SPEC section 4) and its
 * derivation from averaged FE displacements (paper Eqs. 19-21).
 * p: fraction of the angular pitch, [0, 1), periodic; delta: mesh compression along
 * the line of action (m); k_m: secant stiffness (N/m), mesh force = k_m * delta.
 * A surface is immutable once created: every const function on it is thread-safe. */
#ifndef GEARBENCH_MESH_H
#define GEARBENCH_MESH_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gb_mesh_surface gb_mesh_surface;

/* A surface on the rectangular grid p[np] (strictly ascending, in [0, 1)) x delta[nd]
 * (strictly ascending, > 0, m), values k[i * nd + j] (N/m) at (p[i], delta[j]), all > 0
 * and finite. np >= 1, nd >= 1 (np = nd = 1 is a constant). Arrays are copied.
 * Interpolation: bicubic Hermite with Steffen nodal slopes (periodic in p, one-sided
 * at the ends of delta), so it is C1, passes through every node exactly and never
 * overshoots along a grid line (no ringing at the tooth-engagement step). All
 * coefficients are computed here; eval never allocates. NULL and GB_EINVAL on a bad
 * grid, GB_ENOMEM. */
gb_mesh_surface *gb_mesh_surface_create(const double *p, size_t np, const double *delta,
                                        size_t nd, const double *k);
/* A constant stiffness k (N/m, > 0 and finite) with contact loss: a 1 x 1 grid at
 * (p = 0, delta = GB_MESH_CONSTANT_DELTA_M), the delta being only a placeholder. */
#define GB_MESH_CONSTANT_DELTA_M 1e-6
gb_mesh_surface *gb_mesh_surface_constant(double k);
/* Load the long-form CSV `pitch_fraction,delta_m,stiffness_N_per_m` (any row order,
 * rectangular grid: every (p, delta) pair exactly once; blank lines and lines starting
 * with '#' are comments). GB_ENOINPUT if unreadable, GB_EDATA (with the file and line
 * number) for a wrong header, a non-numeric/NaN/Inf field, a pitch fraction outside
 * [0, 1), a non-positive compression or stiffness, a duplicate point (both lines) or
 * a missing grid point (named by its coordinates); GB_ENOMEM. */
gb_mesh_surface *gb_mesh_surface_load(const char *path);
/* Write it in the same long form, atomically (gb_atomic_open/commit), p outer and
 * delta inner, %.17g so that load(write(s)) reproduces s bit for bit.
 * GB_ECANTCREAT, GB_EIO. */
int gb_mesh_surface_write(const gb_mesh_surface *s, const char *path);
/* The same, with `comment` (may be NULL; several lines split at '\n') written first
 * as '#' lines: provenance for shipped surfaces. */
int gb_mesh_surface_write_comment(const gb_mesh_surface *s, const char *path,
                                  const char *comment);
void gb_mesh_surface_destroy(gb_mesh_surface *s);

/* k_m (N/m) at (p, delta): p (any finite value) wrapped into [0, 1) and interpolated
 * periodically, delta (m) clamped to the grid's range [delta[0], delta[nd-1]] (flat
 * outside: dk/ddelta = 0 there), 0 for delta <= 0 (contact loss; the force k * delta
 * stays continuous). C1 in both arguments inside the grid (the integrator's Newton
 * iteration relies on it). Optional derivatives dk/dp (N/m per unit pitch fraction)
 * and dk/ddelta (N/m^2) (NULL to skip); both 0 for delta <= 0. A NaN delta or a
 * non-finite p gives NaN (and NaN derivatives). Thread-safe, no allocation; about
 * 10 ns per call (bench/bench_mesh_eval). */
double gb_mesh_surface_eval(const gb_mesh_surface *s, double p, double delta,
                            double *dk_dp, double *dk_ddelta);

/* The grid (views owned by the surface, valid until destroy; any pointer may be NULL
 * to skip it): p[np], delta[nd], k[np * nd] with k[i * nd + j] at (p[i], delta[j]). */
void gb_mesh_surface_grid(const gb_mesh_surface *s, size_t *np, size_t *nd,
                          const double **p, const double **delta, const double **k);

/* Stiffness zones along the pitch: the per-pitch mean m(p) = mean_j k(p, delta[j])
 * sampled finely and split at the mid level (min m + max m) / 2 into alternating
 * low and high zones (for the paper's gearbox: double and triple tooth contact).
 * A surface whose m varies by less than 1 % of its mean is one zone. */
typedef struct gb_mesh_zone {
    double p_start, p_end;  /* [p_start, p_end) in [0, 1); p_end < p_start wraps past 1 */
    int high;               /* 1: stiffer than the mid level (more teeth in contact) */
    double mean_N_per_m;    /* mean of m(p) over the zone */
} gb_mesh_zone;
/* Fill up to max_zones zones (in order of p_start; only the last may wrap past
 * p = 1) and their count in *n_zones (which may exceed max_zones:
 * only the first max_zones are written). A single zone is [0, 1). GB_OK or GB_EINVAL. */
int gb_mesh_surface_zones(const gb_mesh_surface *s, gb_mesh_zone *zones, size_t max_zones,
                          size_t *n_zones);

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
