/* The tachometer (docs/tach.md, docs/angle.md): pulses or edge lists or an angle channel -> checked
 * edges -> edge angles (ideal, calibrated or corrected tape) -> the spline theta(t);
 * the elapsed-time IAS and the whole-revolution angle grid that starts on stripe 0. */
#include "gearbench/tach.h"
#include "common/big_alloc.h"
#include "gearbench/error.h"
#include "common/trace.h"
#include "dsp_internal.h"
#include "tach_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct gb_tach {
    int ppr;
    size_t count;
    double *times, *angles;
    gb_shaft_angle *sa;
    gb_pulse_report report;
    double *stripes;     /* [ppr] or NULL (ideal tape) */
    int first_stripe;
};

void gb_tach_options_init(gb_tach_options *opt, int ppr)
{
    memset(opt, 0, sizeof *opt);
    opt->ppr = ppr;
    gb_edge_options_init(&opt->edges);
    opt->policy = GB_PULSES_REFUSE;
    opt->tolerance = 0.35;
    opt->tape_correction = 0;
    opt->tape_angles = NULL;
}

void gb_tach_destroy(gb_tach *tach)
{
    if (tach == NULL)
        return;
    free(tach->times);
    free(tach->angles);
    gb_shaft_angle_destroy(tach->sa);
    free(tach->stripes);
    gb_pulse_report_clear(&tach->report);
    free(tach);
}

static int check_options(const gb_tach_options *opt)
{
    if (opt == NULL)
        return gb_error_set(GB_EINVAL, "tach options are NULL");
    if (opt->ppr <= 0 || opt->ppr > 1000000)
        return gb_error_set(GB_EINVAL, "pulses per revolution must be in [1, 1000000], not %d", opt->ppr);
    if (opt->policy != GB_PULSES_REFUSE && opt->policy != GB_PULSES_REPAIR)
        return gb_error_set(GB_EINVAL, "unknown pulse policy %d", (int)opt->policy);
    if (!(opt->tolerance > 0.0 && opt->tolerance < 0.5))
        return gb_error_set(GB_EINVAL, "pulse check tolerance must be in (0, 0.5), not %g", opt->tolerance);
    if (opt->tape_correction && opt->tape_angles != NULL)
        return gb_error_set(GB_EINVAL, "tape correction and calibration stripe angles are exclusive");
    if ((opt->tape_correction || opt->tape_angles != NULL) && opt->ppr < 2)
        return gb_error_set(GB_EINVAL, "a tape geometry needs ppr >= 2");
    return GB_OK;
}

/* angle of edge index i (any i >= 0) counted from stripe 0 of revolution 0 */
static double stripe_angle(const gb_tach *t, size_t i)
{
    size_t P = (size_t)t->ppr;
    return t->stripes[i % P] + 2.0 * M_PI * (double)(i / P);
}

/* Takes ownership of times[n] (malloc'd), also on failure. */
static gb_tach *tach_build(double *times, size_t n, const gb_tach_options *opt)
{
    gb_tach *t = calloc(1, sizeof *t);
    if (t == NULL) {
        free(times);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    t->ppr = opt->ppr;
    t->times = times;
    t->count = n;
    t->report.first_bad_time = NAN;
    if (gb_pulses_check_wheel(&t->times, &t->count, opt->ppr, opt->policy, opt->tolerance, &t->report) != GB_OK)
        goto fail;
    gb_trace_mark("pulse check");
    const size_t P = (size_t)opt->ppr;
    if (t->count < P + 1 || t->count < 4) {
        gb_error_set(GB_EDATA, "%zu edges do not make one whole revolution (ppr %d)", t->count, opt->ppr);
        goto fail;
    }
    if (opt->tape_angles != NULL || opt->tape_correction) {
        if ((t->stripes = malloc(P * sizeof *t->stripes)) == NULL) {
            gb_error_set(GB_ENOMEM, "out of memory");
            goto fail;
        }
    }
    if (opt->tape_angles != NULL) {
        int o = 0;
        if (gb_tape_match(opt->tape_angles, opt->ppr, t->times, t->count, &o) != GB_OK)
            goto fail;
        memcpy(t->stripes, opt->tape_angles, P * sizeof *t->stripes);
        t->first_stripe = o;
    } else if (opt->tape_correction) {
        double *a = malloc(P * sizeof *a);
        if (a == NULL) {
            gb_error_set(GB_ENOMEM, "out of memory");
            goto fail;
        }
        if (gb_tape_estimate(t->times, t->count, opt->ppr, a) != GB_OK) {
            free(a);
            goto fail;
        }
        /* canonical numbering: stripe 0 follows the stripe that deviates most from
         * the nominal width (the butt joint), the same in every recording of the tape */
        size_t jmax = 0;
        double dmax = -1.0;
        for (size_t j = 0; j < P; j++) {
            double w = (j + 1 < P ? a[j + 1] : 2.0 * M_PI) - a[j];
            double dev = fabs(w - 2.0 * M_PI / (double)P);
            if (dev > dmax) {
                dmax = dev;
                jmax = j;
            }
        }
        size_t c = (jmax + 1) % P;
        for (size_t i = 0; i < P; i++) {
            size_t src = (i + c) % P;
            t->stripes[i] = a[src] - a[c] + (i + c >= P ? 2.0 * M_PI : 0.0);
        }
        free(a);
        t->first_stripe = (int)((P - c) % P);
    }
    if ((t->angles = malloc(t->count * sizeof *t->angles)) == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        goto fail;
    }
    for (size_t k = 0; k < t->count; k++) {
        if (t->stripes != NULL) {
            size_t s = (size_t)t->first_stripe;
            t->angles[k] = stripe_angle(t, s + k) - stripe_angle(t, s);
        } else {
            t->angles[k] = 2.0 * M_PI * (double)k / (double)P;
        }
    }
    if ((t->sa = gb_shaft_angle_create(t->times, t->angles, t->count)) == NULL)
        goto fail;
    gb_trace_mark("spline");
    return t;
fail:
    gb_tach_destroy(t);
    return NULL;
}

gb_tach *gb_tach_from_pulses(const double *x, size_t n, double fs, const gb_tach_options *opt)
{
    if (check_options(opt) != GB_OK)
        return NULL;
    double *times = NULL;
    size_t count = 0;
    if (gb_edges_detect(x, n, fs, &opt->edges, &times, &count) != GB_OK)
        return NULL;
    return tach_build(times, count, opt);
}

static size_t stream_min = GB_TACH_STREAM_MIN;
size_t gb_tach_stream_min(void) { return stream_min; }
void gb_tach_stream_min_set(size_t samples) { stream_min = samples; }

int gb_tach_options_check(const gb_tach_options *opt) { return check_options(opt); }

gb_tach *gb_tach_from_edges_owned(double *times, size_t n, const gb_tach_options *opt)
{
    return tach_build(times, n, opt);
}

gb_tach *gb_tach_from_edges(const double *times, size_t n, const gb_tach_options *opt)
{
    if (check_options(opt) != GB_OK)
        return NULL;
    if (times == NULL || n == 0) {
        gb_error_set(GB_EDATA, "no edge times");
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(times[i])) {
            gb_error_set(GB_EDATA, "edge time %zu is not finite", i);
            return NULL;
        }
        if (i > 0 && !(times[i] > times[i - 1])) {
            gb_error_set(GB_EDATA, "edge times are not increasing at edge %zu (%.9g s after %.9g s)",
                         i, times[i], times[i - 1]);
            return NULL;
        }
    }
    double *copy = malloc(n * sizeof *copy);
    if (copy == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    memcpy(copy, times, n * sizeof *copy);
    return tach_build(copy, n, opt);
}

gb_tach *gb_tach_from_angle(const double *angle, size_t n, double fs, double counts_per_rev,
                            const gb_tach_options *opt)
{
    if (check_options(opt) != GB_OK)
        return NULL;
    if (angle == NULL || n < 2) {
        gb_error_set(GB_EDATA, "an angle channel needs at least 2 samples");
        return NULL;
    }
    if (!(fs > 0.0) || !isfinite(fs) || !(counts_per_rev >= 0.0) || !isfinite(counts_per_rev)) {
        gb_error_set(GB_EINVAL, "angle channel: bad sample rate %g or counts per revolution %g",
                     fs, counts_per_rev);
        return NULL;
    }
    double *y = malloc(n * sizeof *y);
    if (y == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    double scale = counts_per_rev > 0.0 ? 2.0 * M_PI / counts_per_rev : 1.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(angle[i])) {
            free(y);
            gb_error_set(GB_EDATA, "angle channel is not finite at sample %zu", i);
            return NULL;
        }
        y[i] = angle[i] * scale;
    }
    if (y[n - 1] < y[0])
        for (size_t i = 0; i < n; i++)
            y[i] = -y[i];
    gb_theta_curve curve;
    if (gb_theta_curve_init(&curve, y, n, fs) != GB_OK) {
        free(y);
        return NULL;
    }
    const double step = 2.0 * M_PI / opt->ppr;
    double k0 = ceil(y[0] / step), k1 = floor(y[n - 1] / step);
    if (!(k1 - k0 + 1.0 >= fmax(4.0, opt->ppr + 1.0))) {
        double turns = (y[n - 1] - y[0]) / (2.0 * M_PI);
        free(y);
        gb_error_set(GB_EDATA, "the angle channel turns %.3g revolutions: not one whole revolution "
                     "with %d knots per revolution", turns, opt->ppr);
        return NULL;
    }
    if (k1 - k0 + 1.0 > 1e9) {
        free(y);
        gb_error_set(GB_ENOMEM, "too many knots (%.3g)", k1 - k0 + 1.0);
        return NULL;
    }
    size_t m = (size_t)(k1 - k0 + 1.0);
    double *times = malloc(m * sizeof *times);
    gb_tach *t = calloc(1, sizeof *t);
    if (times == NULL || t == NULL || (t->angles = malloc(m * sizeof *t->angles)) == NULL) {
        free(y);
        free(times);
        gb_tach_destroy(t);
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    size_t cursor = 0;
    for (size_t j = 0; j < m; j++) {
        times[j] = gb_theta_curve_invert(&curve, (k0 + (double)j) * step, &cursor);
        t->angles[j] = step * (double)j;
    }
    free(y);
    /* a flat stretch can give two knots one time apart of zero: the channel stalls */
    for (size_t j = 1; j < m; j++) {
        if (!(times[j] > times[j - 1])) {
            gb_error_set(GB_EDATA, "the angle channel stands still near t = %.6f s", times[j]);
            free(times);
            gb_tach_destroy(t);
            return NULL;
        }
    }
    t->ppr = opt->ppr;
    t->times = times;
    t->count = m;
    t->report.first_bad_time = NAN;
    double km = fmod(k0, (double)opt->ppr);
    if (km < 0.0)
        km += opt->ppr;
    t->first_stripe = (int)km;
    if ((t->sa = gb_shaft_angle_create(t->times, t->angles, t->count)) == NULL) {
        gb_tach_destroy(t);
        return NULL;
    }
    return t;
}

/* accessors tolerate NULL (a failed constructor's result) instead of crashing */
size_t gb_tach_edge_count(const gb_tach *tach) { return tach ? tach->count : 0; }
const double *gb_tach_edge_times(const gb_tach *tach) { return tach ? tach->times : NULL; }
const double *gb_tach_edge_angles(const gb_tach *tach) { return tach ? tach->angles : NULL; }
const gb_shaft_angle *gb_tach_shaft_angle(const gb_tach *tach) { return tach ? tach->sa : NULL; }
const gb_pulse_report *gb_tach_report(const gb_tach *tach) { return tach ? &tach->report : NULL; }
const double *gb_tach_stripe_angles(const gb_tach *tach) { return tach ? tach->stripes : NULL; }
int gb_tach_first_stripe(const gb_tach *tach) { return tach ? tach->first_stripe : 0; }
int gb_tach_ppr(const gb_tach *tach) { return tach ? tach->ppr : 0; }

double gb_tach_mean_rpm(const gb_tach *tach)
{
    if (tach == NULL)
        return NAN;
    size_t n = tach->count;
    return 60.0 / (2.0 * M_PI) * (tach->angles[n - 1] - tach->angles[0]) /
           (tach->times[n - 1] - tach->times[0]);
}

int gb_tach_ias(const gb_tach *tach, double **t_mid, double **rpm, size_t *n)
{
    if (tach == NULL || t_mid == NULL || rpm == NULL || n == NULL)
        return gb_error_set(GB_EINVAL, "gb_tach_ias: NULL argument");
    size_t m = tach->count - 1;
    double *tm = malloc(m * sizeof *tm), *r = malloc(m * sizeof *r);
    if (tm == NULL || r == NULL) {
        free(tm);
        free(r);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    const double k = 60.0 / (2.0 * M_PI);
    for (size_t i = 0; i < m; i++) {
        double dt = tach->times[i + 1] - tach->times[i];
        tm[i] = 0.5 * (tach->times[i] + tach->times[i + 1]);
        r[i] = k * (tach->angles[i + 1] - tach->angles[i]) / dt;
    }
    *t_mid = tm;
    *rpm = r;
    *n = m;
    return GB_OK;
}

int gb_tach_angle_grid(const gb_tach *tach, size_t samples_per_rev, double margin_s,
                       double *theta_start, size_t *revolutions, double **t_query)
{
    if (tach == NULL || theta_start == NULL || revolutions == NULL || t_query == NULL)
        return gb_error_set(GB_EINVAL, "gb_tach_angle_grid: NULL argument");
    *t_query = NULL;
    *revolutions = 0;
    if (samples_per_rev < 2 || samples_per_rev > ((size_t)1 << 26))
        return gb_error_set(GB_EINVAL, "samples per revolution must be in [2, 2^26], not %zu",
                            samples_per_rev);
    if (!(margin_s >= 0.0) || !isfinite(margin_s))
        return gb_error_set(GB_EINVAL, "angle grid margin must be >= 0 s, not %g", margin_s);
    const size_t P = (size_t)tach->ppr, n = tach->count;
    size_t k = (P - (size_t)tach->first_stripe % P) % P;   /* first edge of stripe 0 */
    while (k < n && tach->times[k] < margin_s)
        k += P;
    double t_end = tach->times[n - 1] - margin_s;
    if (k >= n || !(t_end > tach->times[k]))
        return gb_error_set(GB_EDATA, "not one whole revolution fits between %.6g s margins of "
                            "the %.6g s of edges", margin_s, tach->times[n - 1] - tach->times[0]);
    double th0 = tach->angles[k];
    double th1 = gb_shaft_angle_at(tach->sa, t_end);
    double revs = floor((th1 - th0) / (2.0 * M_PI) * (1.0 + 1e-12));
    if (!(revs >= 1.0))
        return gb_error_set(GB_EDATA, "not one whole revolution fits between %.6g s margins (%.3g "
                            "revolutions from the first stripe 0)", margin_s, (th1 - th0) / (2.0 * M_PI));
    if (revs * (double)samples_per_rev > (double)(SIZE_MAX / sizeof(double) / 2))
        return gb_error_set(GB_ENOMEM, "angle grid too large (%.3g points)", revs * (double)samples_per_rev);
    size_t R = (size_t)revs, m = R * samples_per_rev;
    double *tq = gb_big_alloc(m * sizeof *tq);
    if (tq == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    int rc = gb_shaft_angle_times_uniform(tach->sa, th0, samples_per_rev, m, tq);
    if (rc != GB_OK) {
        free(tq);
        return rc;
    }
    *theta_start = th0;
    *revolutions = R;
    *t_query = tq;
    return GB_OK;
}
