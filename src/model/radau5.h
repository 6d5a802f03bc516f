/* Private to src/model: the three-stage Radau IIA integrator (order 5, L-stable) of
 * Hairer & Wanner, "Solving ODEs II", section IV.8 (their RADAU5: simplified Newton
 * iteration on the transformed stage system, one real and one complex linear system,
 * embedded error estimate filtered by (gamma I - J)^-1, Gustafsson step control and the
 * collocation polynomial for dense output), specialised to the first-order form of a
 * second-order system of GB_NDOF coordinates: the state is y = [u, w] (16 values) and the
 * Jacobian is [[0, I], [A, B]] with A = d w' / d u and B = d w' / d w (8 x 8). The two
 * 16 x 16 systems (gamma I - J) x = r then reduce exactly, by block elimination, to one
 * 8 x 8 system (gamma^2 I - gamma B - A) x_u = r_w + (gamma I - B) r_u, x_w = gamma x_u
 * - r_u. Steps never cross a caller-given limit (a time where the right-hand side is
 * less smooth, e.g. a mesh-surface cell edge). Plan then execute: nothing allocates. */
#ifndef GB_MODEL_RADAU5_H
#define GB_MODEL_RADAU5_H

#include "gearbench/model.h"

/* f(t, y) into f[16]; non-zero = failure (the step is retried smaller). */
typedef int (*gb_radau5_rhs)(double t, const double y[GB_NSTATE], double f[GB_NSTATE],
                             void *user);
/* The Jacobian's lower blocks at (t, y), row-major 8 x 8: A = d w'/d u, B = d w'/d w. */
typedef int (*gb_radau5_jac)(double t, const double y[GB_NSTATE], double A[GB_NDOF * GB_NDOF],
                             double B[GB_NDOF * GB_NDOF], void *user);

typedef struct gb_radau5 {
    gb_radau5_rhs f;
    gb_radau5_jac jac;
    void *user;
    double rtol, atol[GB_NSTATE];
    double t, h, hold;                 /* current time, next step, last accepted step */
    double y[GB_NSTATE], f0[GB_NSTATE];/* state at t and f(t, y) */
    double told;                       /* the last step spans [told, t] */
    double cont[4][GB_NSTATE];         /* its collocation polynomial (dense output) */
    double A[GB_NDOF * GB_NDOF], B[GB_NDOF * GB_NDOF];
    /* LU of gamma1^2 I - gamma1 B - A (real) and of the complex gamma2 one */
    double lu1[GB_NDOF * GB_NDOF], lu2r[GB_NDOF * GB_NDOF], lu2i[GB_NDOF * GB_NDOF];
    int piv1[GB_NDOF], piv2[GB_NDOF];
    double g1, g2r, g2i, h_lu;         /* the gammas and the step of the factorisation */
    double z[3][GB_NSTATE];            /* stage increments of the last step */
    double theta, faccon, hacc, erracc;
    int first, reject, have_jac, jac_fresh, have_lu, started;
    long steps, rejected, nfe, njac, nlu;
} gb_radau5;

/* Plan: tolerances (rtol > 0, atol[16] > 0, the weights atol_i + rtol |y_i|). */
void gb_radau5_init(gb_radau5 *r, gb_radau5_rhs f, gb_radau5_jac jac, void *user, double rtol,
                    const double atol[GB_NSTATE]);
/* Start at (t0, y0) with an initial step guess h0 > 0; GB_ESOLVER when f fails. */
int gb_radau5_reset(gb_radau5 *r, double t0, const double y0[GB_NSTATE], double h0);
/* One accepted step that ends at or before t_limit (> r->t; exactly on it when the step
 * reaches it). GB_ESOLVER when the step collapses or f / jac keep failing. */
int gb_radau5_step(gb_radau5 *r, double t_limit);
/* Dense output of the last step at t in [r->told, r->t] (extrapolates outside). */
void gb_radau5_dense(const gb_radau5 *r, double t, double y[GB_NSTATE]);

#endif
