/* src/dsp/tach_internal.h — numerics shared by the tachometer files (not public):
 * cubic Hermite interpolation and inversion of a uniformly sampled angle theta[k]
 * (pulse synthesis, angle channels), the shaft angle spline's inversion on a uniform
 * angle grid, and the tape-share estimator behind
 * gb_tape_estimate / gb_tape_match (Resor et al. 2005). */
#ifndef GB_TACH_INTERNAL_H
#define GB_TACH_INTERNAL_H

#include "gearbench/tach.h"
#include "dsp_internal.h"

#include "../common/sample_source.h"

#include <stddef.h>

/* gb_edges_detect on samples [i0, i0 + n) of src (edge times from sample i0), read a
 * window at a time: the same edges to the bit and the same errors, holding no more than
 * a window and the edge list. *whole = 1 (GB_OK, no edges) when the channel needs the
 * detector's whole-channel path (levels that are not two distinct ones or that drift
 * through the threshold: AC coupling): the caller then reads it whole. */
/* Pulse channels up to this many samples (64 MB as doubles: 5.5 minutes at 25.6 kHz) are
 * read whole, one pass over the file; longer ones a window at a time, four passes (the
 * extremes, two histograms, the crossings): memory bounded either way. */
enum { GB_TACH_STREAM_MIN = 1 << 23 };
/* The threshold in force (GB_TACH_STREAM_MIN; the tests set 0 to stream every channel). */
size_t gb_tach_stream_min(void);
void gb_tach_stream_min_set(size_t samples);

/* check of a tach's options (gb_tach_from_*'s GB_EINVAL cases) and the tach from edge
 * times it takes ownership of (malloc'd; freed on failure too): for the recording-facing
 * tach in src/chain (gb_tach_from_file_pulses). */
int gb_tach_options_check(const gb_tach_options *opt);
gb_tach *gb_tach_from_edges_owned(double *times, size_t n, const gb_tach_options *opt);

int gb_edges_detect_source(const gb_sample_source *src, size_t i0, size_t n, double fs,
                           const gb_edge_options *opt, double **times, size_t *count, int *whole);


/* A uniformly sampled, non-decreasing angle y[n] (n >= 2) at `rate` Hz from t = 0,
 * read as a C1 piecewise cubic Hermite curve whose slopes come from fourth-order
 * central differences (second order near the ends), extended linearly beyond both
 * ends with the end slopes. */
typedef struct gb_theta_curve {
    const double *y;         /* y[i - off] is sample i (off = 0 but for the streamed synthesis,
                                whose window holds the samples every call reads) */
    size_t off;
    size_t n;
    double y_first, y_last;  /* samples 0 and n - 1 (the streamed synthesis: +inf until known) */
    double rate;
    double slope0, slope1;   /* rad/s at the ends, for the linear extensions */
} gb_theta_curve;

/* Fills the end slopes; GB_EDATA when y is not finite or decreases anywhere (the
 * message names the sample), or when an end slope is not positive. */
int gb_theta_curve_init(gb_theta_curve *c, const double *y, size_t n, double rate);
/* Slope (rad/s) at sample i. */
double gb_theta_curve_slope(const gb_theta_curve *c, size_t i);
/* theta(t), t in s, any t (linear extension outside the record). */
double gb_theta_curve_eval(const gb_theta_curve *c, double t);
/* t (s) with theta(t) = target, the first such t for a flat stretch. `*cursor` is the
 * sample interval the walk starts from and ends on, so that ascending targets cost
 * O(n + targets) in total (any order works). Targets below y[0] or above y[n-1] are
 * solved on the linear extensions. */
double gb_theta_curve_invert(const gb_theta_curve *c, double target, size_t *cursor);

/* gb_shaft_angle_at (the same bits) walking: *w (zero-initialised, one per spline)
 * keeps the piece of the last call and its coefficients, so that ascending times cost
 * O(1) each instead of a binary search and two divisions. Any order works. */
typedef struct gb_shaft_angle_walk {
    size_t i;
    int ready;
    double c2, c3;
} gb_shaft_angle_walk;
double gb_shaft_angle_at_walk(const gb_shaft_angle *sa, double t, gb_shaft_angle_walk *w);

/* gb_shaft_angle_times for the angles theta0 + 2 pi j / per_rev, j < m (computed as
 * a caller would fill them), without the array: to rounding level (1e-16 of the time)
 * the same times, by a vectorised series + one Newton step on the gently varying
 * pieces of a real shaft and gb_shaft_angle_times's walk elsewhere. GB_EINVAL when an
 * angle leaves the spline's range. */
int gb_shaft_angle_times_uniform(const gb_shaft_angle *sa, double theta0, size_t per_rev,
                                 size_t m, double *t_out);
/* The spline's slopes dtheta/dt (rad/s) at its knots, [*n] (the knots' count), owned
 * by sa. */
const double *gb_shaft_angle_knot_slopes(const gb_shaft_angle *sa, size_t *n);

/* The same for the grid points j0 <= j < j1 only, into t_out[j1 - j0]: each time has
 * the bits the whole grid's t_out[j] has. *piece: where the walk over the spline's
 * pieces starts (0 the first time) and ends (for the next range of the same grid:
 * ranges taken in ascending order cost O(points + pieces) in all). */
int gb_shaft_angle_times_uniform_range(const gb_shaft_angle *sa, double theta0, size_t per_rev,
                                       size_t j0, size_t j1, double *t_out, size_t *piece);

/* Average share of the revolution (fraction, sums to 1 over the tape) of each of the
 * `ppr` intervals that start at edge i (i mod ppr, i = 0 the first edge), from the
 * interval times divided by the time of the ppr intervals centred on them, over a
 * whole number of revolutions. GB_EDATA with fewer than 2 ppr + 1 edges. */
int gb_tape_shares(const double *times, size_t count, int ppr, double *share);

#endif
