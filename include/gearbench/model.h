/* gearbench/model.h — the 8-DOF worm gear lumped-parameter model (paper section 2, as
 * corrected by docs/model.md), its parameter file (docs/model.md), the numerical bench
 * that turns a simulation into a recording, modes, the RK4 stability check and statics.
 *
 * Coordinates q = [x_w y_w z_w theta_w x_g y_g z_g theta_g] (m, m, m, rad, m, m, m, rad):
 * worm axis along y, gear axis along x, centre distance along z. Each rotation is the
 * nominal rigid motion plus a vibration: theta_w = Omega t + u_w with Omega = C_R * speed,
 * theta_g = Omega_g t + u_g with Omega_g chosen so that v . q_nominal = 0
 * (Omega_g = -C_H (Z_w / Z_g) Omega). Translations have no nominal part. The integrated
 * state is y[16] = [u[8], w[8]]: u = q - q_nominal (the "vibration"), w = du/dt.
 *
 * Sign conventions (all four hand/rotation cases):
 * - delta = v . q = v . u > 0 is mesh compression (the transmission error of paper Eq. 12,
 *   docs/tach.md's te sign: positive when the worm leads the gear);
 * - bearing forces are the forces the body applies to its bearing (spring + damper),
 *   positive along +x, +y, +z: in statics bearing = -(mesh + friction) force on the body;
 * - torque_worm is the input-shaft torque, positive when it drives the worm forward;
 * - theta_worm / theta_gear channels are the total angles in the q frame (signed);
 *   the tach channels are synthesised from C_R theta_w and -C_H C_R theta_g, which grow
 *   positively in each shaft's direction of rotation.
 *
 * Thread safety: a gb_params is plain data; a gb_model is read-only after creation and
 * may be shared by threads (the rhs and jacobian callbacks allocate nothing and write
 * only their outputs); a gb_stepper belongs to one thread. */
#ifndef GEARBENCH_MODEL_H
#define GEARBENCH_MODEL_H

#include "gearbench/api.h"

#include <stddef.h>

#include "gearbench/progress.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- parameters (docs/model.md) --------------------------------------------------- */

#define GB_NDOF 8
#define GB_NSTATE 16
#define GB_PATH_MAX 4096

typedef enum gb_normal_force {
    GB_NORMAL_TOTAL = 0,    /* elastic k_m delta + the mesh's viscous force (default) */
    GB_NORMAL_ELASTIC = 1   /* k_m delta alone (the paper's printed f_f = mu K_f q) */
} gb_normal_force;

typedef enum gb_integrator_kind {
    GB_INTEGRATOR_CVODE = 0, /* SUNDIALS CVODE, BDF, dense analytic Jacobian */
    GB_INTEGRATOR_RK4 = 1,   /* classical fixed-step Runge-Kutta, stability-checked */
    GB_INTEGRATOR_RADAU5 = 2 /* Radau IIA order 5 (Hairer's RADAU5), analytic Jacobian,
                                steps end on the mesh surface's pitch-cell edges (default) */
} gb_integrator_kind;

/* Every key of the parameter file, in SI units (field names carry the unit). The file
 * and --set use the parameter file's units (mm, deg, rpm); gb_params_set/format convert. A
 * gb_params is self-contained (no pointers), so it can be copied by assignment. */
typedef struct gb_params {
    /* [gearbox] */
    int hand;                    /* C_H: +1 right (key hand = right), -1 left */
    int rotation;                /* C_R: +1 cw (key rotation = cw), -1 ccw */
    int worm_starts;             /* Z_w >= 1 */
    int gear_teeth;              /* Z_g >= 1 */
    double module_m;             /* key module_mm; informative (the radii are used) */
    double pressure_angle_rad;   /* phi_n, key pressure_angle_deg, (0, pi/2) */
    double lead_angle_rad;       /* key lead_angle_deg; NAN when absent. The model always
                                    derives lambda from the radii and only warns (see
                                    gb_params_warnings) when this one disagrees > 0.1 % */
    double worm_radius_m;        /* R_w, key worm_radius_mm (paper: base radius 16 mm) */
    double gear_radius_m;        /* R_g, key gear_radius_mm (45.2 mm) */
    /* [inertia] */
    double worm_mass_kg, worm_inertia_kgm2, gear_mass_kg, gear_inertia_kgm2;
    /* [stiffness] */
    double bearing_N_per_m;      /* k_b on all six translations unless overridden below */
    double bearing_worm_N_per_m[3]; /* keys bearing_worm_x|y|z_N_per_m; NAN = k_b */
    double bearing_gear_N_per_m[3]; /* keys bearing_gear_x|y|z_N_per_m; NAN = k_b */
    double shaft_torsional_Nm_per_rad; /* k_t, motor to worm */
    char mesh_surface[GB_PATH_MAX];    /* surface CSV, resolved against the parameter
                                          file's folder by gb_params_load; "" = none */
    double mesh_constant_N_per_m;      /* > 0 overrides the surface; 0 = not set */
    double mesh_scale;                 /* key mesh_scale: k_m of the surface or the
                                          constant times this (default 1), the factor
                                          a calibration (docs/fit.md) may free */
    /* [damping] */
    double alpha_per_s;          /* Rayleigh mass coefficient (1/s), >= 0 */
    double beta_s;               /* Rayleigh stiffness coefficient (s), >= 0 */
    /* [friction] */
    double mu;                   /* >= 0 */
    gb_normal_force normal_force;
    /* [operation] */
    double worm_speed_rad_s;     /* key worm_speed_rpm (magnitude, >= 0) */
    double gear_torque_Nm;       /* resistant torque on the gear, against its rotation */
    /* Motor speed ripple (a bench's speed controller is not perfect, paper 5.2.2): the
     * motor angle driving the input shaft spring is Omega t + C_R r(t) with
     * r(t) = (a speed / w_r) sin(w_r t), i.e. a motor speed speed (1 + a cos(w_r t)).
     * a = speed_ripple_fraction (key speed_ripple_pct, peak % of the speed, [0, 50],
     * default 0 = none); w_r = 2 pi speed_ripple_Hz (key speed_ripple_hz), or, when
     * speed_ripple_order > 0 (key speed_ripple_order, orders of the worm revolution),
     * w_r = order * speed: a ripple locked to the worm. Both > 0 is refused; a > 0 needs
     * one of them. The nominal rotations carry the ripple (theta_w nominal = Omega t +
     * C_R r, the gear's by Omega_g / Omega) and u is measured from them, so the shaft
     * twist stays u_w and the ripple acts as the nominal motion's inertial load. Statics,
     * modes and the rk4 check ignore the ripple (zero mean). */
    double speed_ripple_fraction;
    double speed_ripple_Hz;
    double speed_ripple_order;
    /* Speed and torque laws (docs/model.md "Speed and torque laws"): "" = none (the
     * constant worm_speed_rpm / gear_torque_Nm above), "ramp:V0:V1:SECONDS" or a CSV
     * path (time_s,value; resolved against the parameter file's folder like
     * mesh_surface). Keys speed_profile (rpm) and torque_profile (N m). The law's t = 0
     * is the first recorded sample (after settle_s); the settling runs at the law's
     * value there. A speed law excludes the speed ripple. gb_model_create reads them
     * (gb_law_create). */
    char speed_profile[GB_PATH_MAX];
    char torque_profile[GB_PATH_MAX];
    /* [simulation] */
    gb_integrator_kind integrator;
    double step_s;               /* rk4 step request; the step used is the largest
                                    divisor of 1/sample_rate_Hz not above it */
    double rtol, atol;           /* cvode tolerances on the deviation from the operating
                                    point: atol for u (m or rad), atol * sample_rate_Hz
                                    for w */
    double duration_s;           /* recorded length after settling, > 0 */
    double settle_s;             /* simulated and discarded first, >= 0 */
    double sample_rate_Hz;       /* output rate, > 0 */
    int worm_ppr, gear_ppr;      /* tach tapes, >= 1 */
    /* Not a file key (gb_params_init: 0; no file or --set reaches it): non-zero asks the
     * simulation for a periodic record (docs/model.md "The periodic record"): after the
     * settling, one period of the excitation (a worm revolution) is integrated and the
     * rest of the record is that period repeated, exact for a periodic steady state.
     * Honoured with radau5 at a constant operating point whose excitation repeats every
     * worm revolution (no speed or torque law, no speed_ripple_hz, a whole
     * speed_ripple_order); otherwise the whole record is integrated as with 0. Set by a
     * caller that simulates many nearby models of one steady test (the fit, docs/fit.md). */
    int periodic_record;
} gb_params;

/* The paper's gearbox: Tables 3 and 7 (RH CW, Z 1/30, m 3 mm, phi_n 20 deg, R_w 16 mm,
 * R_g 45.2 mm, mu 0.05, alpha 1 1/s, beta 5e-4 s, k_b 1e8 N/m, k_t 5.5e5 N m/rad), the
 * mass and inertia estimates of docs/model.md, lead angle absent (derived), no mesh stiffness
 * source (mesh_surface "" and mesh_constant 0: set one before gb_model_create),
 * 1200 rpm, 8 N m, no speed ripple, radau5 rtol 1e-6 atol 1e-12, duration 1 s, settle 0.1 s, 25600 Hz,
 * 25/215 ppr, rk4 step 1e-5 s. Always GB_OK. */
GB_API int gb_params_init(gb_params *p);

/* Read an INI file (libinih) over the current values of *p (call gb_params_init
 * first). mesh_surface is resolved relative to the file's folder. Fails with
 * GB_ENOINPUT when the file cannot be opened, GB_ECONFIG with "FILE:LINE: ..." naming
 * the key for an unknown section/key, a malformed or out-of-range value or a syntax
 * error. On failure *p may be partly updated. */
GB_API int gb_params_load(gb_params *p, const char *path);

/* Apply one "section.key=value" (file units, spaces around '=' allowed). Unknown key:
 * GB_ECONFIG "unknown parameter 'x.y'"; bad value: GB_ECONFIG naming the key. A
 * relative mesh_surface is taken relative to the current directory. */
GB_API int gb_params_set(gb_params *p, const char *assignment);

/* Check ranges and consistency: every numeric key within its physical range (the
 * table of docs/model.md "Ranges"); a mesh stiffness source; one speed-ripple
 * frequency. GB_ECONFIG naming the key, the value, the range and what it stands for
 * ("simulation.step_s = 1e-30 s is outside [1e-09, 0.01] s (...)") on the first
 * violation; GB_OK otherwise. gb_params_load and gb_params_set refuse an out-of-range
 * value the same way when they read it. */
GB_API int gb_params_validate(const gb_params *p);

/* The physical range of a numeric key ("section.key"), in file units (mm, deg, rpm,
 * ...), inclusive; *unit the file unit ("" for counts and ratios). GB_ECONFIG for an
 * unknown key, GB_EINVAL for a key without a numeric range (a choice or a path). */
GB_API int gb_params_range(const char *key, double *lo, double *hi, const char **unit);
/* GB_OK when `value` (file units) is within the range of `key`, else GB_ECONFIG with
 * the message of gb_params_validate. */
GB_API int gb_params_check_value(const char *key, double value);

/* Non-fatal remarks (the lead angle disagreeing with tan(lambda) = Z_w R_g / (Z_g R_w)
 * by more than 0.1 %), one per line, into buf[n] (always NUL-terminated when n > 0).
 * Returns the number of warnings. */
GB_API size_t gb_params_warnings(const gb_params *p, char *buf, size_t n);

/* The keys, "section.key", in file order: i < gb_params_key_count(). NULL beyond. */
GB_API size_t gb_params_key_count(void);
GB_API const char *gb_params_key_name(size_t i);
/* Format the value of `key` in file units ("right", "1200", "0.0005", "" for an absent
 * optional value) into buf[n]; gb_params_set(key=buf) restores it exactly (%.17g).
 * GB_ECONFIG for an unknown key, GB_EINVAL when buf is too small. */
GB_API int gb_params_format(const gb_params *p, const char *key, char *buf, size_t n);

/* The default parameter file: $GEARBENCH_PARAMS if set and not empty (GB_ENOINPUT when
 * it cannot be read), else the shipped worm-gear.ini found by gb_data_path (the data
 * folder's lookup order: gearbench/data.h). Its path goes into buf[n]; GB_ENOINPUT naming
 * the folders tried when there is none, GB_EINVAL when buf is too small. Every model
 * command without --params uses this. */
GB_API int gb_params_default_path(char *buf, size_t n);

/* "cvode", "rk4" or "radau5" (the parameter file's spelling; "?" for anything else). */
GB_API const char *gb_integrator_name(gb_integrator_kind k);
/* The integrator named `name` (any case): GB_OK, or GB_ECONFIG naming the choices. */
GB_API int gb_integrator_parse(const char *name, gb_integrator_kind *kind);

/* ---- speed and torque laws (docs/model.md "Speed and torque laws") ------------------- */

/* A value against time: the motor's imposed worm speed (rpm, every value in (0, 30000])
 * or the load torque on the gear (N m, [-1e6, 1e6]). Linear between its points (a ramp
 * is two), the first value before the first point and the last after the last; so the
 * speed is continuous, the motor angle (its integral) exact and C1, the acceleration
 * piecewise constant. Read-only after creation; may be shared by threads. */
typedef struct gb_law gb_law;

typedef enum gb_law_kind { GB_LAW_SPEED = 0, GB_LAW_TORQUE = 1 } gb_law_kind;

/* From a spec: "ramp:V0:V1:SECONDS" (V0 at t = 0 to V1 at t = SECONDS > 0, case-
 * insensitive "ramp:") or the path of a CSV file of lines "time_s,value" (an optional
 * header line, blank lines and '#' comments skipped; at least 2 points; times strictly
 * increasing, at least 1e-9 s apart, within [-1e9, 1e9] s). NULL with GB_EINVAL (a malformed ramp), GB_ECONFIG (a
 * ramp value out of range), GB_ENOINPUT (no file), GB_EDATA "FILE:LINE: ..." (a
 * malformed line, a time not after the previous one, a value out of range), GB_ENOMEM. */
GB_API gb_law *gb_law_create(gb_law_kind kind, const char *spec);
/* From n >= 2 points t[n] (s, increasing by at least 1e-9 s, within [-1e9, 1e9]) and
 * v[n] (rpm or N m, in the kind's range), copied.
 * NULL with GB_EDATA naming the point, GB_EINVAL, GB_ENOMEM. */
GB_API gb_law *gb_law_from_points(gb_law_kind kind, const double *t, const double *v, size_t n);
GB_API void gb_law_destroy(gb_law *law);
/* GB_OK when spec is not a ramp (a file is read by gb_law_create) or a valid one; the
 * ramp's error otherwise. Reads no file. */
GB_API int gb_law_check_spec(gb_law_kind kind, const char *spec);
/* The value at t (s): rpm or N m. */
GB_API double gb_law_value(const gb_law *law, double t);
/* d value / dt at t (per s): the segment's slope inside, 0 outside (at a point: the
 * slope of the segment that starts there). */
GB_API double gb_law_slope(const gb_law *law, double t);
/* The integral of the value from t0 to t1 (rpm s or N m s; rpm s / 60 = revolutions),
 * exact (piecewise quadratic). */
GB_API double gb_law_integral(const gb_law *law, double t0, double t1);
/* The points (owned by the law): returns n, *t and *v (either may be NULL). */
GB_API size_t gb_law_points(const gb_law *law, const double **t, const double **v);
GB_API gb_law_kind gb_law_get_kind(const gb_law *law);

/* ---- the model ------------------------------------------------------------------------ */
typedef struct gb_model gb_model;

/* Validate the parameters and build the model: geometry, matrices, and the mesh
 * stiffness (the constant when mesh_constant_N_per_m > 0, else the surface file,
 * loaded here), and the speed and torque laws when given (gb_law_create; errors
 * prefixed "operation.speed_profile: "). With a law, the model's copy of the
 * parameters (gb_model_params) holds the law's value at the simulation's start
 * (t = -settle_s on the law's clock) as worm_speed_rad_s / gear_torque_Nm: the
 * operating point the statics, the modes and the rk4 check use. NULL with
 * GB_ECONFIG / GB_ENOINPUT / GB_EDATA / GB_ENOMEM. */
GB_API gb_model *gb_model_create(const gb_params *p);
GB_API void gb_model_destroy(gb_model *m);

/* The parameters the model was built from (a copy owned by the model). */
GB_API const gb_params *gb_model_params(const gb_model *m);

/* Geometry: lambda (rad) derived from the radii; C1 = cos(phi_n) sin(lambda),
 * C2 = cos(phi_n) cos(lambda), C3 = sin(phi_n); C_H, C_R. */
GB_API double gb_model_lead_angle(const gb_model *m);
GB_API void gb_model_coefficients(const gb_model *m, double *c1, double *c2, double *c3,
                           int *c_h, int *c_r);
/* v[8] = [n, R_w n_x, -n, -R_g n_y] with n = [C1 C_R, -C2 C_H C_R, C3]: delta = v . q. */
GB_API void gb_model_mesh_vector(const gb_model *m, double v[GB_NDOF]);
/* t[8] = [s, R_w s_x, -s, -R_g s_y], s = C_R [cos lambda, C_H sin lambda, 0]:
 * the friction generalised force is f_f = mu N t (on the left-hand side of Eq. 1). */
GB_API void gb_model_friction_vector(const gb_model *m, double t[GB_NDOF]);
/* Nominal speeds (rad/s, signed in the q frame): Omega = C_R speed and Omega_g (with a
 * speed law: at the simulation's start). */
GB_API void gb_model_nominal_speeds(const gb_model *m, double *omega_w, double *omega_g);
/* The model's laws (owned by the model; NULL when none). The law's clock is the
 * simulation time less settle_s: law time 0 is the first recorded sample. */
GB_API const gb_law *gb_model_speed_law(const gb_model *m);
GB_API const gb_law *gb_model_torque_law(const gb_model *m);
/* The motor angle turned since the simulation's start, along the rotation (rad, >= 0
 * for t >= 0): speed t without a law, the law's integral with one (the nominal worm
 * angle is C_R times it, plus the ripple's term when there is one), and its first two
 * derivatives (rad/s, rad/s^2; either pointer may be NULL). */
GB_API double gb_model_motor_angle(const gb_model *m, double t, double *speed, double *accel);

/* M[64] row-major: diag(m_w, m_w, m_w, J_w, m_g, m_g, m_g, J_g). */
GB_API void gb_model_mass(const gb_model *m, double M[GB_NDOF * GB_NDOF]);
/* K[64] row-major for a mesh stiffness k_mesh (N/m): k_mesh v v^T + the supports
 * (bearing springs on the six translations, k_t on theta_w). Symmetric, PSD. */
GB_API void gb_model_stiffness(const gb_model *m, double k_mesh, double K[GB_NDOF * GB_NDOF]);
/* Only the mesh part, k_mesh v v^T (paper Eqs. 7-11). */
GB_API void gb_model_mesh_stiffness(const gb_model *m, double k_mesh, double K[GB_NDOF * GB_NDOF]);

/* k_m(p, delta) (N/m): p = fraction of the angular pitch, delta compression (m); 0 for
 * delta <= 0 (contact loss). Optional derivatives (NULL to skip). */
GB_API double gb_model_mesh_k(const gb_model *m, double p, double delta, double *dk_dp,
                       double *dk_ddelta);
/* The pitch fraction for a total worm angle theta_w: frac(Z_w C_R theta_w / 2 pi). */
GB_API double gb_model_pitch_fraction(const gb_model *m, double theta_w);

/* The first-order system y' = f(t, y), y = [u, w] as described at the top, in the GSL
 * odeiv2 calling convention (params = the gb_model). Returns GB_OK (= GSL_SUCCESS). */
GB_API int gb_model_rhs(double t, const double y[GB_NSTATE], double dydt[GB_NSTATE], void *model);
/* Its Jacobian dfdy[256] (row-major, d f_i / d y_j) and df/dt[16], analytic. */
GB_API int gb_model_jacobian(double t, const double y[GB_NSTATE], double *dfdy, double dfdt[GB_NSTATE],
                      void *model);

/* Everything the model knows at one instant; filled by gb_model_evaluate and passed to
 * observers. Generalised forces act on the left-hand side of M q'' + ... = f_e, so
 * M q'' = external - mesh - viscous - friction - bearing (paper Table 8):
 *   mesh     = k_m delta v            (elastic mesh force, K_mesh q)
 *   viscous  = alpha M w + beta K_mesh w   (Rayleigh, on the vibration only)
 *   friction = mu N t                  (f_f)
 *   bearing  = K_s u + beta K_s w     (bearing springs/dampers, input shaft k_t)
 *   external = the load torque on theta_g (and nothing else). */
typedef struct gb_model_state {
    double t;                           /* s, simulation time (from 0, settling included) */
    double q[GB_NDOF], qdot[GB_NDOF];   /* total coordinates and velocities */
    double u[GB_NDOF], w[GB_NDOF];      /* vibration part and its velocity */
    double qddot[GB_NDOF];              /* accelerations */
    double pitch_fraction;              /* p */
    double delta;                       /* m, v . q */
    double k_mesh;                      /* N/m, k_m(p, delta) */
    double mesh_force;                  /* N, k_m delta + beta k_m v.w (elastic + viscous) */
    double normal_force;                /* N, the N friction uses (>= 0) */
    double input_torque;                /* N m, shaft torque, positive driving */
    double bearing_worm[3], bearing_gear[3]; /* N, force on each bearing (x, y, z) */
    double mesh[GB_NDOF], viscous[GB_NDOF], friction[GB_NDOF], bearing[GB_NDOF],
           external[GB_NDOF];
} gb_model_state;

/* Fill *s from (t, y). Never allocates. */
GB_API int gb_model_evaluate(const gb_model *m, double t, const double y[GB_NSTATE], gb_model_state *s);

/* Mechanical energy of the vibration (J): 1/2 w.M.w + 1/2 u.K_s.u - f_e.u (the constant
 * load's potential) + the mesh potential (1/2 k delta^2 for delta > 0 with a constant
 * stiffness; the integral of the surface force at the current p otherwise). Conserved
 * without damping, friction and motor (speed 0), with or without the constant load. */
GB_API double gb_model_energy(const gb_model *m, double t, const double y[GB_NSTATE]);

/* ---- statics, modes, RK4 stability ---------------------------------------------------- */

/* The mean operating point: the equilibrium of the vibration under the load, with the
 * mesh stiffness averaged over the pitch, k(delta) = mean_p k_m(p, delta), and the mean
 * friction. q[8] = u (translations in m, rotation offsets in rad), *mesh_force =
 * k delta (N), *input_torque (N m, positive driving). Any output may be NULL.
 * GB_ESOLVER when the fixed point does not converge; GB_EDATA for contact loss under
 * a load that needs contact. */
GB_API int gb_statics(const gb_params *p, double q[GB_NDOF], double *mesh_force, double *input_torque);
/* Same on an existing model. */
GB_API int gb_model_statics(const gb_model *m, double q[GB_NDOF], double *mesh_force,
                     double *input_torque);

/* The pitch-averaged secant mesh stiffness kbar(delta) (N/m, mean over 128 pitch
 * positions; delta <= 0 is taken as 0+, the teeth just touching) and, when tangent is not
 * NULL, the tangent d(kbar delta)/d delta: the stiffness gb_model_modes linearises with. */
GB_API double gb_model_mean_stiffness(const gb_model *m, double delta, double *tangent);

typedef struct gb_mode {
    double frequency_hz;     /* undamped natural frequency */
    double damping_ratio;    /* alpha / (2 omega) + beta omega / 2 (> 1: overdamped) */
    char dof[8];             /* dominant DOF by kinetic energy share: "x_w", "theta_w", ... */
    double shape[GB_NDOF];   /* mass-normalised mode shape (phi^T M phi = 1), largest
                                component positive */
} gb_mode;

/* Modes of K phi = omega^2 M phi (LAPACKE_dsygv) with K = gb_model_stiffness at the
 * tangent mesh stiffness d(k delta)/d delta of the mean operating point (pitch
 * averaged). modes[8] ascending in frequency; *n = 8. */
GB_API int gb_modes(const gb_params *p, gb_mode modes[GB_NDOF], size_t *n);
GB_API int gb_model_modes(const gb_model *m, gb_mode modes[GB_NDOF], size_t *n);

/* Is the classical RK4 step `step_s` stable for the linearised first-order system at
 * the mean operating point (eigenvalues by LAPACKE_dgeev, including damping and the
 * friction coupling, worst case over the pitch)? *max_stable_step (may be NULL) gets
 * the largest stable step (|1 + z + z^2/2 + z^3/6 + z^4/24| <= 1 for every z = h lambda,
 * by bisection). GB_OK when stable; GB_EUNSTABLE when not, with a message (also
 * copied into msg[n] when msg != NULL) naming the mode: its dominant DOF, natural
 * frequency, eigenvalue and the largest stable step. */
GB_API int gb_rk4_check(const gb_params *p, double step_s, double *max_stable_step, char *msg,
                 size_t n);
GB_API int gb_model_rk4_check(const gb_model *m, double step_s, double *max_stable_step, char *msg,
                       size_t n);

/* ---- the Campbell diagram (docs/campbell.md) ------------------------------------------- */

/* The model's natural frequencies over a worm speed range, the order lines f = k rpm / 60
 * (k per worm revolution: the mesh orders h Z_w, h = 1..harmonics, and the orders
 * asked) and the crossing speeds where a line meets a mode. What the modes depend on:
 * the operating point's torque only (through the static mesh compression and the
 * tangent mesh stiffness, gb_model_modes); the speed does not enter M or K (no
 * gyroscopic or centrifugal terms in the model). So the modes are taken at each speed's
 * torque: the model's constant gear_torque_Nm, or, when the parameters carry a torque
 * law and a speed law, the torque law's value at the first law time the speed law
 * reaches that speed (a speed the law never reaches takes the time of its nearest
 * point); a torque law without a speed law is refused (no torque per speed). */
typedef struct gb_campbell_options {
    double rpm_min, rpm_max;   /* worm speed range, 0 < rpm_min < rpm_max <= 30000 */
    size_t n_speeds;           /* grid points, [2, 100000]; 0: 201 */
    const double *orders;      /* more order lines (per worm revolution, each in (0, 1e4]); may be NULL */
    size_t n_orders;           /* <= 64 */
    int harmonics;             /* mesh harmonics 1..harmonics of Z_w, [0, 64] (0: none) */
} gb_campbell_options;

typedef struct gb_campbell_line {
    double order;    /* per worm revolution */
    int harmonic;    /* h for the mesh order h Z_w; 0 for an order asked */
} gb_campbell_line;

typedef struct gb_campbell_crossing {
    size_t line;            /* index into lines */
    size_t mode;            /* 0-based, ascending frequency at that speed */
    double rpm;             /* worm speed where order rpm / 60 = f_mode(rpm) */
    double frequency_hz;    /* = order rpm / 60 */
    double damping_ratio;   /* the mode's, there */
    double torque_Nm;       /* the operating point's torque there */
    char dof[8];            /* the mode's dominant DOF there */
} gb_campbell_crossing;

/* Read-only after gb_campbell_compute; free with gb_campbell_destroy. */
typedef struct gb_campbell {
    size_t n_speeds;
    double *rpm;             /* [n_speeds], evenly spaced from rpm_min to rpm_max */
    double *torque_Nm;       /* [n_speeds] */
    size_t n_modes;          /* GB_NDOF */
    double *frequency_hz;    /* [n_speeds * n_modes], one row per speed, ascending */
    double *damping_ratio;   /* [n_speeds * n_modes] */
    char (*dof)[8];          /* [n_speeds * n_modes] dominant DOF */
    size_t n_lines;
    gb_campbell_line *lines; /* the mesh harmonics first, then the orders asked */
    size_t n_crossings;
    gb_campbell_crossing *crossings;   /* ascending in rpm (ties: by line, then mode) */
    int torque_varies;       /* 0: one operating point (the modes are the same at every speed) */
} gb_campbell;

/* Compute the diagram for the model m (its laws as above). Crossings: a constant
 * torque gives the closed form rpm = 60 f / k for every mode f and line k with the
 * speed inside [rpm_min, rpm_max]; a varying torque brackets the sign changes of
 * k rpm / 60 - f(rpm) on the grid and bisects them with the modes recomputed (to 1e-9
 * of the speed). GB_EINVAL for bad options (naming the option and value), the modes'
 * and statics' errors. *out NULL on error. */
GB_API int gb_campbell_compute(const gb_model *m, const gb_campbell_options *opt, gb_campbell **out);
GB_API void gb_campbell_destroy(gb_campbell *c);

/* ---- time integration ------------------------------------------------------------------- */
typedef struct gb_stepper gb_stepper;

typedef struct gb_stepper_options {
    gb_integrator_kind integrator;
    double step_s;        /* rk4: the fixed step */
    double rtol, atol;    /* cvode */
    int skip_rk4_check;   /* non-zero: do not refuse an unstable rk4 step (tests) */
} gb_stepper_options;

/* Options from the model's parameters (integrator, step_s, rtol, atol). */
GB_API void gb_stepper_options_from_params(gb_stepper_options *opt, const gb_params *p);

/* Plan an integrator for the model (borrowed; must outlive the stepper). rk4 runs
 * gb_model_rk4_check first unless told not to (GB_EUNSTABLE). Both integrate the
 * deviation from the state given to gb_stepper_reset, so that the tolerances (and the
 * rounding) apply to the vibration about the operating point. NULL on error. */
GB_API gb_stepper *gb_stepper_create(const gb_model *m, const gb_stepper_options *opt);
/* Set the state y[16] at time t0. */
GB_API int gb_stepper_reset(gb_stepper *st, double t0, const double y0[GB_NSTATE]);
/* Advance to t_out (>= current time) and return y(t_out) (cvode: CV_NORMAL, i.e. its
 * own steps and interpolated output; rk4: ceil((t_out - t) / step) equal steps, which is
 * the requested step when it divides the interval). GB_ESOLVER with CVODE's flag name
 * (or rk4 divergence) on failure. Never allocates. */
GB_API int gb_stepper_advance(gb_stepper *st, double t_out, double y[GB_NSTATE]);
/* Steps taken and right-hand-side evaluations so far. */
GB_API void gb_stepper_stats(const gb_stepper *st, long *steps, long *rhs_evals);
GB_API void gb_stepper_destroy(gb_stepper *st);

/* The numerical bench that turns a simulation into a recording (gb_simulate,
 * gb_simulate_observe, gb_simulate_sink) is in gearbench/bench.h. */

#ifdef __cplusplus
}
#endif
#endif
