/* Private to src/model: the three-stage Radau IIA integrator (order 5, L-stable) of
 * Hairer & Wanner, "Solving ODEs II", section IV.8 (their RADAU5: simplified Newton
 * iteration on the transformed stage system, one real and one complex linear system,
 * embedded error estimate filtered by (gamma I - J)^-1, Gustafsson step control and the
 * collocation polynomial for dense output), specialised to the first-order form of a
 * second-order system of GB_NDOF coordinates: the state is y = [u, w] (16 values) and the
 * Jacobian is [[0, I], [A, B]] with A = d w' / d u and B = d w' / d w (8 x 8). The two
 * 16 x 16 systems (gamma I - J) x = r then reduce exactly, by block elimination, to one
 * 8 x 8 system (gamma^2 I - gamma B - A) x_u = r_w + (gamma I - B) r_u, x_w = gamma x_u
 * - r_u; and as A and B are a diagonal plus the same rank-two column space (the mesh and
 * the friction), that one is a diagonal plus rank two: Woodbury's identity and a 2 x 2
 * system, O(8) per factorisation and per solve. Steps never cross a caller-given limit (a time where the right-hand side is
 * less smooth, e.g. a mesh-surface cell edge). Plan then execute: nothing allocates. */
#ifndef GB_MODEL_RADAU5_H
#define GB_MODEL_RADAU5_H

#include "model/model_internal.h"

/* f(t, y) into f[16]; non-zero = failure (the step is retried smaller). */
typedef int (*gb_radau5_rhs)(double t, const double y[GB_NSTATE], double f[GB_NSTATE],
                             void *user);
/* The Jacobian's lower blocks at (t, y) in factored form (model_internal.h): A = d w'/d u
 * = diag(a) + U P^T, B = d w'/d w = diag(b) + U Q^T, of rank two beyond the diagonal. */
typedef int (*gb_radau5_jac)(double t, const double y[GB_NSTATE], gb_model_jac_factors *J,
                             void *user);

typedef struct gb_radau5 {
    gb_radau5_rhs f;
    gb_radau5_jac jac;
    void *user;
    double rtol, atol[GB_NSTATE];
    double t, h, hold;                 /* current time, next step, last accepted step */
    double y[GB_NSTATE], f0[GB_NSTATE];/* state at t and f(t, y) */
    double told;                       /* the last step spans [told, t] */
    double cont[4][GB_NSTATE];         /* its collocation polynomial (dense output) */
    gb_model_jac_factors J;
    /* The factorisations of S = g^2 I - g B - A = diag(d) - U W^T for g = gamma1 (real)
     * and gamma2 (complex): D^-1, W = g Q + P, Y = D^-1 U and C^-1 = (I - W^T Y)^-1 */
    double dinv1[GB_NDOF], w1[GB_NDOF][2], y1[GB_NDOF][2], ci1[2][2];
    double dinv2r[GB_NDOF], dinv2i[GB_NDOF], w2r[GB_NDOF][2], w2i[GB_NDOF][2];
    double y2r[GB_NDOF][2], y2i[GB_NDOF][2], ci2r[2][2], ci2i[2][2];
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
/* The same from a step's copy: its span [told, tnew] and polynomial cont (r->cont of
 * that step), the same bits as gb_radau5_dense gave then. */
void gb_radau5_dense_poly(const double cont[4][GB_NSTATE], double told, double tnew, double t,
                          double y[GB_NSTATE]);

#endif
