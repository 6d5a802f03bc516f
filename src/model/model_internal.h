/* Internals of the LP model shared by the src/model sources: the model struct and the
 * right-hand side / Jacobian at a given pitch fraction (so that statics, modes and
 * the stability check can pick p without going through time). Not installed. */
#ifndef GB_MODEL_INTERNAL_H
#define GB_MODEL_INTERNAL_H

#include "gearbench/mesh.h"
#include "gearbench/model.h"

struct gb_model {
    gb_params p;
    double lambda, c1, c2, c3;
    int ch, cr;
    double v[GB_NDOF];      /* delta = v . q */
    double t[GB_NDOF];      /* friction generalised direction */
    double mass[GB_NDOF];   /* diagonal of M */
    double ks[GB_NDOF];     /* diagonal support stiffness: bearings, k_t on theta_w */
    double ext[GB_NDOF];    /* constant external generalised force (load torque) */
    double omega_w, omega_g;/* nominal speeds, signed, rad/s */
    double ripple_g;        /* Omega_g / Omega: the gear's share of the motor ripple */
    double pz;              /* dp/du_w = Z_w C_R / 2 pi */
    double dp_dt;           /* nominal dp/dt = Z_w speed / 2 pi */
    double k_const;         /* > 0: constant mesh stiffness, surf unused */
    gb_mesh_surface *surf;
    /* the laws (docs/model.md "Speed and torque laws"); NULL: constant. Law time is
     * t - law_t0 (law_t0 = the settling's whole samples, llround(settle_s fs) / fs); the motor angle is
     * (2 pi / 60) (integral of the speed law from -law_t0 to t - law_t0). */
    gb_law *speed_law, *torque_law;
    double law_t0;
};

/* The motor's total angle along the rotation, its speed and acceleration at t (rad,
 * rad/s, rad/s^2) under the speed law; 0 (nothing written) without one. */
int gb_model_speed_law_at(const gb_model *m, double t, double r[3]);

/* k_m with derivatives (any may be NULL). */
double gb_model_k_internal(const gb_model *m, double p, double delta, double *dk_dp,
                           double *dk_dd);

/* Accelerations dydt (may be NULL) and, when s != NULL, the full state report,
 * at pitch fraction p. */
void gb_model_core(const gb_model *m, double p, const double y[GB_NSTATE],
                   double dydt[GB_NSTATE], gb_model_state *s);

/* The Jacobian's lower blocks in factored form, A = d w'/d u = diag(a) + U P^T and
 * B = d w'/d w = diag(b) + U Q^T: supports and Rayleigh damping on the diagonal, the
 * mesh (U column 0 = M^-1 v) and the friction (column 1 = mu M^-1 t) of rank two;
 * the upper blocks are [0, I]. U, P, Q are 8 x 2, row-major. */
typedef struct gb_model_jac_factors {
    double a[GB_NDOF], b[GB_NDOF];
    double U[GB_NDOF][2], P[GB_NDOF][2], Q[GB_NDOF][2];
} gb_model_jac_factors;

/* The factors at pitch fraction p: the same matrix as gb_model_jacobian_core's lower
 * blocks (force_contact 0), to rounding. */
void gb_model_jacobian_factors(const gb_model *m, double p, const double y[GB_NSTATE],
                               gb_model_jac_factors *J);

/* Jacobian (row-major 16 x 16) at pitch fraction p; dfdt (may be NULL) is the explicit
 * time derivative through p at the nominal speed. force_contact: evaluate the mesh
 * stiffness at max(delta, 0+) so that a linearisation about delta = 0 keeps the mesh. */
void gb_model_jacobian_core(const gb_model *m, double p, const double y[GB_NSTATE],
                            double *dfdy, double *dfdt, int force_contact);

/* Pitch fraction at time t for vibration angle u_w. */
double gb_model_pitch_at(const gb_model *m, double t, double u_w);

/* The first time after t (s) at which the pitch fraction, with the vibration angle held
 * at u_w, reaches a pitch node of the mesh surface: there k_m is only C1 in p, and a
 * one-step integrator does best to end a step on it. INFINITY when there is none to
 * predict (constant stiffness, a single pitch node, the shaft at rest, a speed ripple). */
double gb_model_next_pitch_node(const gb_model *m, double t, double u_w);

/* Pitch-averaged secant stiffness at compression delta (clamped to > 0) and its
 * derivative d kbar / d delta (may be NULL). */
double gb_model_mean_k(const gb_model *m, double delta, double *dk_dd);

/* Statics in model terms: u[8], delta (m) and the pitch-averaged secant k. */
int gb_model_statics_core(const gb_model *m, double u[GB_NDOF], double *delta, double *k);

/* Names of the DOFs, "x_w" ... "theta_g". */
extern const char *const gb_model_dof_names[GB_NDOF];

/* ---- the integration the numerical bench observes (src/model/integrate.c) ----------- */
/* What a run is: its output grid and, at the end, the solver's counts. */
typedef struct gb_model_run {
    const gb_model *model;   /* the model integrated */
    double fs;               /* Hz, the output grid: t_j = (n_settle + j) / fs */
    size_t n_settle, n;      /* samples of settling (not observed), samples recorded */
    double h_rk4;            /* s, the rk4 step used (the largest <= step_s dividing 1/fs); 0: cvode */
    long steps, rhs_evals;   /* the solver's counts, filled when the run ends */
    /* a periodic record (gb_params.periodic_record honoured): the period repeated (s, a
     * worm revolution) and the state's change over it, max_i |y_i(t_s + T) - y_i(t_s)| /
     * (atol_i + rtol |y_i|) in the integrator's weights (t_s the settling's end): the
     * remaining transient plus the integrator's error, in tolerances. Above 10 (not
     * settled) the record is integrated on instead, and period_s is 0 with the mismatch
     * kept. period_s 0, mismatch 0: no period was tried. */
    double period_s, period_mismatch;
} gb_model_run;

/* Called at output sample j (j < n: recorded; n <= j < n + extra: past the record, for
 * an observer that needs the angles a little beyond it) with the state there. GB_OK goes
 * on; any other code stops the run with it (the callback sets its message). */
typedef int (*gb_model_sample_fn)(const gb_model_run *run, size_t j, const gb_model_state *s,
                                  void *user);

/* Called once the integrator is ready, before the settling (what the observer sets up
 * only for a run that can start); GB_OK goes on, else the run stops with that code. */
typedef int (*gb_model_start_fn)(const gb_model_run *run, void *user);

/* ---- a periodic record (src/model/stepper.c, docs/model.md "The periodic record") ---- */
/* radau5's accepted steps over one period: each step's span and collocation polynomial
 * (of the deviation from the stepper's reference state ref). */
typedef struct gb_period_tape {
    size_t n, cap;
    double *told, *tnew;     /* [n] the steps' spans, increasing */
    double (*cont)[4][GB_NSTATE];   /* [n] their polynomials */
    double ref[GB_NSTATE];
    size_t hint;             /* the step the last look-up found */
} gb_period_tape;

/* radau5 only (GB_EINVAL otherwise): integrate on from the current time t_s until
 * t_s + period lies inside the last step, with the very steps gb_stepper_advance would
 * take, recording the step that holds t_s and every one after it. The stepper's time
 * stays t_s (its integrator is past it). GB_ENOMEM, the integrator's errors. */
int gb_stepper_record_period(gb_stepper *st, double period, gb_period_tape *tape);
/* y(t) for t inside the recorded steps: the same bits as gb_stepper_advance to t. */
void gb_period_tape_eval(gb_period_tape *tape, double t, double y[GB_NSTATE]);
void gb_period_tape_free(gb_period_tape *tape);
/* The integrator's weight of state i at y (1 / (atol_i + rtol |y_i - ref_i|)); radau5 only. */
double gb_stepper_weight(const gb_stepper *st, int i, const double y[GB_NSTATE]);

/* Integrate m from its statics (docs/model.md): settle for settle_s straight through,
 * then step to every output time of sample_rate_Hz for duration_s (+ extra samples),
 * evaluating the state there and handing it to fn (may be NULL). progress (may be NULL)
 * is told the simulated fraction after the settling and every n/200 recorded samples,
 * after fn; a non-zero return cancels (GB_ECANCELLED "cancelled"). *run (not NULL) is
 * filled before start (may be NULL) and gets the counts at the end. Errors: the statics',
 * the stepper's, fn's. */
int gb_model_integrate(const gb_model *m, size_t extra, gb_model_start_fn start, gb_model_sample_fn fn,
                       void *user, gb_progress_fn progress, void *progress_user, gb_model_run *run);

#endif
