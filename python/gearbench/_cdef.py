"""The C declarations the package uses, for cffi's ABI mode (cffi.FFI.cdef).

GEARBENCH is copied verbatim from include/gearbench/*.h (comments and GB_API left
out; every prototype, struct, enum and #define as the header has it):
python/tests/test_cdef.py checks every declaration here against the headers and
every function against the shared library's symbols, so that a header change
fails the tests instead of silently breaking the ABI.

SYSTEM declares the functions of libc and jansson the package calls: free()
for the arrays the library hands over (gb_tach_ias), and json_dumps()/json_delete()
to turn gb_validation_json's document into text.
"""

GEARBENCH = r"""
#define GB_NDOF 8
#define GB_PATH_MAX 4096

typedef struct json_t json_t;
typedef struct gb_campaign gb_campaign;
typedef struct gb_validation gb_validation;

/* ---- error ---- */
typedef enum gb_status {
    GB_OK = 0,
    GB_ENOMEM = -1,
    GB_EINVAL = -2,
    GB_EDATA = -3,
    GB_ENOINPUT = -4,
    GB_ECANTCREAT = -5,
    GB_EIO = -6,
    GB_ECONFIG = -7,
    GB_ENOTFOUND = -8,
    GB_ESOLVER = -9,
    GB_EUNSTABLE = -10,
    GB_ECHECK = -11,
    GB_ENOTIMPL = -12,
    GB_EBUSY = -13,
    GB_ECANCELLED = -14
} gb_status;
const char *gb_strerror(int code);
int gb_exit_code(int code);
const char *gb_error_message(void);
int gb_error_code(void);
void gb_error_clear(void);

/* ---- recording ---- */
typedef struct gb_recording gb_recording;
typedef struct gb_channel {
    const char *name;
    const char *unit;
    double sample_rate;
    int ppr;
    size_t length;
    const double *data;
} gb_channel;
typedef enum gb_format {
    GB_FORMAT_AUTO = 0,
    GB_FORMAT_HDF5,
    GB_FORMAT_SNDFILE,
    GB_FORMAT_CSV,
    GB_FORMAT_MAT,
    GB_FORMAT_TDMS,
    GB_FORMAT_UFF58
} gb_format;
typedef struct gb_read_options {
    gb_format format;
    const char *names;
    const char *const *channels;
    size_t n_channels;
    double rate_hz;
    const char *const *units;
    size_t n_units;
} gb_read_options;
typedef struct gb_write_options {
    gb_format format;
    int float32;
    int deflate_level;
    int mat_version;
    int uff_binary;
} gb_write_options;
gb_recording *gb_recording_create(void);
void gb_recording_destroy(gb_recording *rec);
int gb_recording_add(gb_recording *rec, const char *name, const char *unit, double sample_rate_hz, const double *data, size_t n);
size_t gb_recording_count(const gb_recording *rec);
int gb_recording_find(const gb_recording *rec, const char *name);
int gb_recording_channel(const gb_recording *rec, size_t index, gb_channel *out);
int gb_recording_get(const gb_recording *rec, const char *name, gb_channel *out);
int gb_recording_set_ppr(gb_recording *rec, size_t index, int ppr);
int gb_recording_set_unit(gb_recording *rec, size_t index, const char *unit);
int gb_recording_set_meta_number(gb_recording *rec, const char *key, double value);
int gb_recording_set_meta_string(gb_recording *rec, const char *key, const char *value);
int gb_recording_get_meta_number(const gb_recording *rec, const char *key, double *value);
int gb_recording_get_meta_string(const gb_recording *rec, const char *key, const char **value);
size_t gb_recording_meta_count(const gb_recording *rec);
const char *gb_recording_meta_key(const gb_recording *rec, size_t index, int *is_number);
gb_recording *gb_recording_read(const char *path, const gb_read_options *opt);
int gb_recording_write(const gb_recording *rec, const char *path, const gb_write_options *opt);
gb_format gb_recording_format(const gb_recording *rec);
const char *gb_format_name(gb_format format);

/* ---- tach ---- */
typedef enum gb_edge_polarity { GB_EDGE_RISING = 0, GB_EDGE_FALLING = 1 } gb_edge_polarity;
typedef enum gb_edge_method {
    GB_EDGE_SINC = 0,
    GB_EDGE_LINEAR = 1
} gb_edge_method;
typedef struct gb_edge_options {
    double threshold;
    double hysteresis;
    gb_edge_polarity polarity;
    gb_edge_method method;
    int sinc_half_width;
} gb_edge_options;
typedef enum gb_pulse_policy {
    GB_PULSES_REFUSE = 0,
    GB_PULSES_REPAIR = 1
} gb_pulse_policy;
typedef enum gb_pulse_fix {
    GB_PULSE_INSERTED = 0,
    GB_PULSE_REMOVED = 1
} gb_pulse_fix;
typedef struct gb_pulse_repair {
    double time_s;
    gb_pulse_fix kind;
} gb_pulse_repair;
typedef struct gb_pulse_report {
    size_t missing;
    size_t extra;
    double first_bad_time;
    size_t n_repairs;
    gb_pulse_repair *repairs;
    size_t uneven;
} gb_pulse_report;
typedef struct gb_tach_options {
    int ppr;
    gb_edge_options edges;
    gb_pulse_policy policy;
    double tolerance;
    int tape_correction;
    const double *tape_angles;
} gb_tach_options;
typedef struct gb_tach gb_tach;
typedef struct gb_te_geometry {
    double pressure_angle_rad;
    double lead_angle_rad;
    double worm_radius_m, gear_radius_m;
    int worm_starts, gear_teeth;
} gb_te_geometry;
typedef struct gb_pulse_synth_options {
    int ppr;
    const double *stripe_angles;
    double duty;
    double low, high;
    double bandwidth;
    double phase;
} gb_pulse_synth_options;
void gb_edge_options_init(gb_edge_options *opt);
void gb_tach_options_init(gb_tach_options *opt, int ppr);
gb_tach *gb_tach_from_pulses(const double *x, size_t n, double fs, const gb_tach_options *opt);
gb_tach *gb_tach_from_edges(const double *times, size_t n, const gb_tach_options *opt);
gb_tach *gb_tach_from_angle(const double *angle, size_t n, double fs, double counts_per_rev, const gb_tach_options *opt);
void gb_tach_destroy(gb_tach *tach);
size_t gb_tach_edge_count(const gb_tach *tach);
const double *gb_tach_edge_times(const gb_tach *tach);
const double *gb_tach_edge_angles(const gb_tach *tach);
const gb_pulse_report *gb_tach_report(const gb_tach *tach);
const double *gb_tach_stripe_angles(const gb_tach *tach);
int gb_tach_first_stripe(const gb_tach *tach);
int gb_tach_ppr(const gb_tach *tach);
double gb_tach_mean_rpm(const gb_tach *tach);
int gb_tach_ias(const gb_tach *tach, double **t_mid, double **rpm, size_t *n);
int gb_tach_angle_grid(const gb_tach *tach, size_t samples_per_rev, double margin_s, double *theta_start, size_t *revolutions, double **t_query);
int gb_te_compute(const gb_tach *worm, const gb_tach *gear, const gb_te_geometry *geom, const double *t_query, size_t m, double *te);
void gb_pulse_synth_options_init(gb_pulse_synth_options *opt, int ppr);
int gb_pulse_synthesize(const double *theta, size_t n_theta, double theta_rate, double *out, size_t n, double fs, const gb_pulse_synth_options *opt, double **edge_times, size_t *n_edges);

/* ---- dsp ---- */
typedef struct gb_orders gb_orders;
typedef enum gb_tach_source {
    GB_TACH_PULSES = 0,
    GB_TACH_EDGES = 1,
    GB_TACH_ANGLE = 2
} gb_tach_source;
typedef struct gb_chain_options {
    const char *tach;
    gb_tach_options tach_opt;
    size_t samples_per_rev;
    size_t mesh_order;
    const char *const *channels;
    size_t n_channels;
    int keep_angle_signals;
    int drop_time_grid;
    gb_tach_source tach_source;
    double counts_per_rev;
    double from_s, to_s;
    double max_speed_variation;
    int jobs;
} gb_chain_options;
typedef struct gb_chain_channel {
    char *name;
    char *unit;
    double *tsa;
    double *orders;
    double index;
    double *angle;
} gb_chain_channel;
typedef struct gb_chain_result {
    gb_tach *tach;
    double mean_rpm;
    size_t revolutions, samples_per_rev, mesh_order;
    double theta_start;
    double *t_query;
    size_t n_channels;
    gb_chain_channel *channels;
    double first_edge_s;
    double last_edge_s;
    double min_rpm, max_rpm;
} gb_chain_result;
int gb_tsa_compute(const double *y, size_t revolutions, size_t samples_per_rev, double *tsa);
gb_orders *gb_orders_create(size_t samples_per_rev);
int gb_orders_execute(gb_orders *o, const double *tsa, double *amplitude, double *phase);
void gb_orders_destroy(gb_orders *o);
void gb_chain_options_init(gb_chain_options *opt);
gb_chain_result *gb_chain_run(const gb_recording *rec, const gb_chain_options *opt);
gb_chain_result *gb_chain_run_file(const char *path, const gb_read_options *ropt, const gb_chain_options *opt);
void gb_chain_result_destroy(gb_chain_result *res);

/* ---- model ---- */
typedef int (*gb_progress_fn)(double fraction, void *user);
typedef enum gb_normal_force {
    GB_NORMAL_TOTAL = 0,
    GB_NORMAL_ELASTIC = 1
} gb_normal_force;
typedef enum gb_integrator_kind {
    GB_INTEGRATOR_CVODE = 0,
    GB_INTEGRATOR_RK4 = 1,
    GB_INTEGRATOR_RADAU5 = 2
} gb_integrator_kind;
typedef struct gb_params {
    int hand;
    int rotation;
    int worm_starts;
    int gear_teeth;
    double module_m;
    double pressure_angle_rad;
    double lead_angle_rad;
    double worm_radius_m;
    double gear_radius_m;
    double worm_mass_kg, worm_inertia_kgm2, gear_mass_kg, gear_inertia_kgm2;
    double bearing_N_per_m;
    double bearing_worm_N_per_m[3];
    double bearing_gear_N_per_m[3];
    double shaft_torsional_Nm_per_rad;
    char mesh_surface[GB_PATH_MAX];
    double mesh_constant_N_per_m;
    double mesh_scale;
    double alpha_per_s;
    double beta_s;
    double mu;
    gb_normal_force normal_force;
    double worm_speed_rad_s;
    double gear_torque_Nm;
    double speed_ripple_fraction;
    double speed_ripple_Hz;
    double speed_ripple_order;
    char speed_profile[GB_PATH_MAX];
    char torque_profile[GB_PATH_MAX];
    gb_integrator_kind integrator;
    double step_s;
    double rtol, atol;
    double duration_s;
    double settle_s;
    double sample_rate_Hz;
    int worm_ppr, gear_ppr;
    int periodic_record;
} gb_params;
typedef struct gb_mode {
    double frequency_hz;
    double damping_ratio;
    char dof[8];
    double shape[GB_NDOF];
} gb_mode;
int gb_params_init(gb_params *p);
int gb_params_load(gb_params *p, const char *path);
int gb_params_set(gb_params *p, const char *assignment);
int gb_params_validate(const gb_params *p);
size_t gb_params_warnings(const gb_params *p, char *buf, size_t n);
size_t gb_params_key_count(void);
const char *gb_params_key_name(size_t i);
int gb_params_format(const gb_params *p, const char *key, char *buf, size_t n);
int gb_params_default_path(char *buf, size_t n);
int gb_simulate(const gb_params *p, gb_recording **out, gb_progress_fn progress, void *user);
int gb_modes(const gb_params *p, gb_mode modes[GB_NDOF], size_t *n);
int gb_statics(const gb_params *p, double q[GB_NDOF], double *mesh_force, double *input_torque);

/* ---- validate ---- */
typedef struct gb_validate_options {
    int jobs;
    gb_progress_fn progress;
    void *progress_user;
    int write_report;
    const char *tool_version;
    const char *date;
} gb_validate_options;
gb_campaign *gb_campaign_load(const char *path);
void gb_campaign_destroy(gb_campaign *c);
int gb_campaign_set(gb_campaign *c, const char *assignment);
int gb_campaign_select(gb_campaign *c, const char *const *names, size_t n);
void gb_validate_options_init(gb_validate_options *opt);
gb_validation *gb_validate_run(const gb_campaign *c, const gb_validate_options *opt);
void gb_validation_destroy(gb_validation *v);
json_t *gb_validation_json(const gb_validation *v, int full, const char *tool_version);
int gb_validate_to_dir(const gb_campaign *c, const char *dir, const gb_validate_options *opt, gb_validation **out);
typedef enum gb_te_tape {
    GB_TE_TAPE_UNCORRECTED = 0,
    GB_TE_TAPE_CALIBRATED = 1,
    GB_TE_TAPE_CORRECTED = 2
} gb_te_tape;
typedef struct gb_te_options {
    gb_te_geometry geom;
    size_t samples_per_rev;
    double from_s, to_s;
    double max_ratio_error;
    const char *worm_name, *gear_name;
    gb_te_tape worm_tape, gear_tape;
    int worm_tape_check, gear_tape_check;
    int drop_signal;
} gb_te_options;
typedef struct gb_te_result {
    size_t revolutions, samples_per_rev, mesh_order;
    double theta_start;
    double *te;
    double *t_query;
    double *tsa;
    double *orders;
    double index;
    double mean_rpm;
    double gear_mean_rpm;
    double speed_ratio;
    double lead_angle_rad;
    double first_edge_s, last_edge_s;
    gb_te_tape worm_tape, gear_tape;
    size_t missing, extra;
    int n_warnings;
    char warnings[2][1024];
} gb_te_result;
const char *gb_te_tape_name(gb_te_tape tape);
void gb_te_options_init(gb_te_options *opt);
gb_te_result *gb_te_run(const gb_tach *worm, const gb_tach *gear, const gb_te_options *opt);
void gb_te_result_destroy(gb_te_result *res);
"""

SYSTEM = r"""
void free(void *ptr);
char *json_dumps(const json_t *json, size_t flags);
void json_delete(json_t *json);
"""
