/* gearbench/mesh.h — the mesh stiffness surface k_m(p, delta) (docs/model.md) and its
 * derivation from averaged FE displacements (paper Eqs. 19-21).
 * p: fraction of the angular pitch, [0, 1), periodic; delta: mesh compression along
 * the line of action (m); k_m: secant stiffness (N/m), mesh force = k_m * delta.
 * A surface is immutable once created: every const function on it is thread-safe. */
#ifndef GEARBENCH_MESH_H
#define GEARBENCH_MESH_H

#include "gearbench/api.h"

#include <stddef.h>
#include <stdio.h>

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
GB_API gb_mesh_surface *gb_mesh_surface_create(const double *p, size_t np, const double *delta,
                                        size_t nd, const double *k);
/* A constant stiffness k (N/m, > 0 and finite) with contact loss: a 1 x 1 grid at
 * (p = 0, delta = GB_MESH_CONSTANT_DELTA_M); the value does not depend on that delta. */
#define GB_MESH_CONSTANT_DELTA_M 1e-6
GB_API gb_mesh_surface *gb_mesh_surface_constant(double k);
/* Load the long-form CSV `pitch_fraction,delta_m,stiffness_N_per_m` (any row order,
 * rectangular grid: every (p, delta) pair exactly once; blank lines and lines starting
 * with '#' are comments). GB_ENOINPUT if unreadable, GB_EDATA (with the file and line
 * number) for a wrong header, a non-numeric/NaN/Inf field, a pitch fraction outside
 * [0, 1), a non-positive compression or stiffness, a duplicate point (both lines) or
 * a missing grid point (named by its coordinates); GB_ENOMEM. */
GB_API gb_mesh_surface *gb_mesh_surface_load(const char *path);
/* Write it in the same long form, atomically (gb_atomic_open/commit), p outer and
 * delta inner, %.17g so that load(write(s)) reproduces s bit for bit.
 * GB_ECANTCREAT, GB_EIO. */
GB_API int gb_mesh_surface_write(const gb_mesh_surface *s, const char *path);
/* The same, with `comment` (may be NULL; several lines split at '\n') written first
 * as '#' lines: provenance for shipped surfaces. */
GB_API int gb_mesh_surface_write_comment(const gb_mesh_surface *s, const char *path,
                                  const char *comment);
/* The same text on an open stream (e.g. stdout); GB_EIO if the stream reports an error. */
GB_API int gb_mesh_surface_print(const gb_mesh_surface *s, FILE *out, const char *comment);
/* Free the surface; NULL is a no-op. */
GB_API void gb_mesh_surface_destroy(gb_mesh_surface *s);

/* k_m (N/m) at (p, delta): p (any finite value) wrapped into [0, 1) and interpolated
 * periodically, delta (m) clamped to the grid's range [delta[0], delta[nd-1]] (flat
 * outside: dk/ddelta = 0 there), 0 for delta <= 0 (contact loss; the force k * delta
 * stays continuous). C1 in both arguments inside the grid (the integrator's Newton
 * iteration relies on it). Optional derivatives dk/dp (N/m per unit pitch fraction)
 * and dk/ddelta (N/m^2) (NULL to skip); both 0 for delta <= 0. A NaN delta or a
 * non-finite p gives NaN (and NaN derivatives). s must be a valid surface (not
 * checked: this is the integrator's inner loop). Thread-safe, no allocation; the cost
 * does not grow with the grid: a uniform bucket table locates the cell on each axis (one
 * step when no bucket holds two nodes, else a walk over the nodes of one bucket), then
 * one bicubic patch is evaluated (the measured cost: docs/mesh.md, bench_mesh_eval). */
GB_API double gb_mesh_surface_eval(const gb_mesh_surface *s, double p, double delta,
                            double *dk_dp, double *dk_ddelta);

/* The grid (views owned by the surface, valid until destroy; any pointer may be NULL
 * to skip it): p[np], delta[nd], k[np * nd] with k[i * nd + j] at (p[i], delta[j]).
 * A NULL surface gives np = nd = 0 and NULL views. */
GB_API void gb_mesh_surface_grid(const gb_mesh_surface *s, size_t *np, size_t *nd,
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
 * only the first max_zones are written). A single zone has p_start = 0, p_end = 1.
 * GB_OK or GB_EINVAL. */
GB_API int gb_mesh_surface_zones(const gb_mesh_surface *s, gb_mesh_zone *zones, size_t max_zones,
                          size_t *n_zones);

/* Geometry the FE reduction needs. */
typedef struct gb_fe_geometry {
    double pressure_angle_rad, lead_angle_rad;   /* phi_n, lambda: (0, pi/2) */
    double worm_radius_m, gear_radius_m;     /* R_w, R_g (> 0) */
    double r_fe_worm_m, r_fe_gear_m;         /* radii of the FE result nodes (Eq. 21; paper
                                                Table 6: 1.0e-4 and 3.5e-4 m) */
} gb_fe_geometry;

/* The FE file: a CSV of averaged nodal results, one row per (pitch fraction, worm
 * torque), header `pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg`, '#' comment
 * and blank lines allowed, any row order. pitch_fraction in [0, 1] (1 is the same mesh
 * state as 0, one pitch later), torque_Nm > 0 is the magnitude of the torque applied
 * to the worm, the eight displacements in m (uthw, uthg: the mean tangential
 * deflections u_theta at the radii r_FE).
 *
 * Sign convention: Eq. 20 exactly as printed,
 *   x_r = C1 (xw - xg - R_w uthw / r_FE,w) + C2 (-yw + yg - R_g uthg / r_FE,g) + C3 (zw - zg),
 * C1 = cos(phi_n) sin(lambda), C2 = cos(phi_n) cos(lambda), C3 = sin(phi_n), with the
 * FE model's axes and circumferential directions oriented so that x_r > 0 is the mesh
 * compression the applied worm torque causes: the loaded worm turns by a negative
 * u_theta,w against the held gear hub, so that its term -C1 R_w theta_w, the largest
 * (paper Fig. 8), is positive. A file from a model with the other orientation gives
 * x_r <= 0 and is refused: flip the signs of its uthw/uthg (and of the translations
 * whose axes differ) first. This FE frame is the paper's Eq. 20; it is not the LP model's
 * q frame of gearbench/model.h, where delta = v . q has +R_w C1 theta_w. */

/* x_r (m) of Eqs. 20-21 for d = {xw, yw, zw, uthw, xg, yg, zg, uthg} (m). */
GB_API double gb_fe_compression(const gb_fe_geometry *g, const double d[8]);

/* One reduced FE row: k_N_per_m = torque_Nm / (R_w x_r_m) (Eq. 19); line is its line
 * in the file. */
typedef struct gb_fe_point {
    double pitch_fraction, torque_Nm, x_r_m, k_N_per_m;
    size_t line;
} gb_fe_point;

/* Read and reduce an FE file: *points (malloc'd, free() it) gets the *n rows sorted by
 * (pitch fraction, torque); *n_pitch positions x *n_torque torques (either may be
 * NULL). Refused with GB_EDATA naming the file and line: a wrong header, a
 * non-numeric or non-finite field, a pitch fraction outside [0, 1], a torque <= 0,
 * x_r <= 0 (the sign convention above), a duplicate (pitch, torque), a missing one
 * (the rows must form a full pitch x torque grid), fewer than 2 torques, or a torque
 * that does not increase along x_r at some position (a stiffer mesh under more load
 * must still compress more). GB_ENOINPUT if unreadable; GB_EINVAL for bad geometry. */
GB_API int gb_fe_read(const char *csv_path, const gb_fe_geometry *g, gb_fe_point **points,
               size_t *n, size_t *n_pitch, size_t *n_torque);

/* The surface from an FE file (read as gb_fe_read): per pitch position, the torque as
 * a monotone (Steffen) cubic function of x_r gives k(delta) = T(delta) / (R_w delta),
 * exact at the FE points, on n_delta (>= 2) log-spaced compressions spanning the range
 * all positions cover (from the largest smallest x_r to the smallest largest x_r: no
 * extrapolation); then periodic interpolation in p (as gb_mesh_surface_eval) onto
 * n_pitch (>= 1) uniform pitch fractions i / n_pitch, exact where they meet an FE
 * position (the paper's Fig. 12). A position at p = 1 is folded onto p = 0 (averaged
 * with it when both exist). Errors as gb_fe_read, plus GB_EDATA when the positions'
 * compression ranges do not overlap, GB_EINVAL for n_pitch/n_delta out of
 * [1 | 2, 100000] or a grid above 1e6 points. */
GB_API gb_mesh_surface *gb_mesh_surface_from_fe(const char *csv_path, const gb_fe_geometry *g,
                                         size_t n_pitch, size_t n_delta);

#ifdef __cplusplus
}
#endif
#endif
