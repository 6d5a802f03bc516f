/* Transmission error from two encoders (paper Eq. 22, docs/tach.md): both shaft angles from
 * their splines on the worm's angle grid, the kinematic part removed, a least-squares line
 * removed. Sign: the model's mesh compression delta (positive when the worm leads). */
#include "gearbench/tach.h"
#include "gearbench/geometry.h"
#include "gearbench/error.h"
#include "tach_internal.h"

#include <math.h>
#include <stdlib.h>

double gb_te_lead_angle(const gb_te_geometry *g)
{
    if (isnan(g->lead_angle_rad) || g->lead_angle_rad == 0.0)
        return gb_worm_lead_angle(g->worm_starts, g->gear_teeth, g->worm_radius_m, g->gear_radius_m);
    return g->lead_angle_rad;
}

/* Eq. 22 a block of the grid at a time (docs/tach.md "The TE in bounded memory"): the
 * geometry's constants, both splines' walks, and the least-squares line's sums of the
 * first pass over the grid. */
struct gb_te_stream {
    const gb_shaft_angle *sw, *sg;
    double lo, hi, w0, w1, g0, g1;    /* both tachs' common range, and each one's */
    double c2rg, ratio;               /* cos(phi_n) cos(lambda) R_g, Z_w / Z_g */
    gb_shaft_angle_walk ww, wg;
    int pass;                         /* 0: summing the line; 1: after rewind */
    size_t m;                         /* values summed */
    double tc;                        /* the first time given: the fit's centre */
    double st, stt, sy, sty;
};

gb_te_stream *gb_te_stream_create(const gb_tach *worm, const gb_tach *gear, const gb_te_geometry *g)
{
    if (worm == NULL || gear == NULL || g == NULL) {
        gb_error_set(GB_EINVAL, "te: NULL argument");
        return NULL;
    }
    if (!(g->pressure_angle_rad > 0.0 && g->pressure_angle_rad < 0.5 * M_PI)) {
        gb_error_set(GB_EINVAL, "pressure angle must be in (0, 90) deg, not %g deg",
                     g->pressure_angle_rad * 180.0 / M_PI);
        return NULL;
    }
    if (!(g->worm_radius_m > 0.0) || !isfinite(g->worm_radius_m) || !(g->gear_radius_m > 0.0) ||
        !isfinite(g->gear_radius_m)) {
        gb_error_set(GB_EINVAL, "worm and gear radii must be > 0 (%g m, %g m)", g->worm_radius_m,
                     g->gear_radius_m);
        return NULL;
    }
    if (g->worm_starts < 1 || g->gear_teeth < 1) {
        gb_error_set(GB_EINVAL, "worm starts and gear teeth must be >= 1 (%d, %d)", g->worm_starts,
                     g->gear_teeth);
        return NULL;
    }
    const double lambda = gb_te_lead_angle(g);
    if (!(lambda > 0.0 && lambda < 0.5 * M_PI)) {
        gb_error_set(GB_EINVAL, "lead angle must be in (0, 90) deg, not %g deg", lambda * 180.0 / M_PI);
        return NULL;
    }
    gb_te_stream *s = calloc(1, sizeof *s);
    if (s == NULL) {
        gb_error_set(GB_ENOMEM, "out of memory");
        return NULL;
    }
    s->sw = gb_tach_shaft_angle(worm);
    s->sg = gb_tach_shaft_angle(gear);
    gb_shaft_angle_range(s->sw, &s->w0, &s->w1, NULL, NULL);
    gb_shaft_angle_range(s->sg, &s->g0, &s->g1, NULL, NULL);
    s->lo = fmax(s->w0, s->g0);
    s->hi = fmin(s->w1, s->g1);
    s->ratio = (double)g->worm_starts / (double)g->gear_teeth;   /* Z_w / Z_g */
    /* C2 R_g (theta_w Z_w/Z_g - theta_g): the gear's lag behind the kinematic position on
     * its base circle, projected on the line of action (Eq. 22 minus its kinematic part) */
    s->c2rg = cos(g->pressure_angle_rad) * cos(lambda) * g->gear_radius_m;
    return s;
}

void gb_te_stream_destroy(gb_te_stream *s)
{
    free(s);
}

int gb_te_stream_raw(gb_te_stream *s, const double *t_query, size_t n, double *te)
{
    if (s == NULL || (n > 0 && (t_query == NULL || te == NULL)))
        return gb_error_set(GB_EINVAL, "gb_te_stream_raw: NULL argument");
    for (size_t j = 0; j < n; j++)
        if (!(t_query[j] >= s->lo && t_query[j] <= s->hi)) {
            const int worm_side = t_query[j] < s->w0 || t_query[j] > s->w1;
            return gb_error_set(GB_EDATA, "t = %.6f s is outside the edges of the %s tach "
                                "[%.6f, %.6f] s", t_query[j], worm_side ? "worm" : "gear",
                                worm_side ? s->w0 : s->g0, worm_side ? s->w1 : s->g1);
        }
    if (s->pass == 0 && s->m == 0 && n > 0)
        s->tc = t_query[0];   /* centre the time axis for a well-conditioned fit */
    /* the grid ascends: each spline walked, not searched */
    for (size_t j = 0; j < n; j++) {
        const double t = t_query[j];
        const double v = s->c2rg * (s->ratio * gb_shaft_angle_at_walk(s->sw, t, &s->ww) -
                                    gb_shaft_angle_at_walk(s->sg, t, &s->wg));
        te[j] = v;
        if (s->pass == 0) {
            const double u = t - s->tc;
            s->st += u;
            s->stt += u * u;
            s->sy += v;
            s->sty += u * v;
        }
    }
    if (s->pass == 0)
        s->m += n;
    return GB_OK;
}

void gb_te_stream_rewind(gb_te_stream *s)
{
    if (s == NULL)
        return;
    s->pass = 1;
    s->ww = (gb_shaft_angle_walk){ 0, 0, 0.0, 0.0 };
    s->wg = (gb_shaft_angle_walk){ 0, 0, 0.0, 0.0 };
}

int gb_te_stream_line(const gb_te_stream *s, double *a, double *b, double *tc)
{
    if (s == NULL || a == NULL || b == NULL || tc == NULL)
        return gb_error_set(GB_EINVAL, "gb_te_stream_line: NULL argument");
    if (s->m < 2)
        return gb_error_set(GB_EINVAL, "the transmission error needs at least 2 times, not %zu", s->m);
    const double dm = (double)s->m;
    const double den = dm * s->stt - s->st * s->st;
    *b = den > 0.0 ? (dm * s->sty - s->st * s->sy) / den : 0.0;
    *a = (s->sy - *b * s->st) / dm;
    *tc = s->tc;
    return GB_OK;
}

int gb_te_compute(const gb_tach *worm, const gb_tach *gear, const gb_te_geometry *geom,
                  const double *t_query, size_t m, double *te)
{
    if (t_query == NULL || te == NULL)
        return gb_error_set(GB_EINVAL, "te: NULL argument");
    gb_te_stream *s = gb_te_stream_create(worm, gear, geom);
    if (s == NULL)
        return gb_error_code();
    if (m < 2) {
        gb_te_stream_destroy(s);
        return gb_error_set(GB_EINVAL, "the transmission error needs at least 2 times, not %zu", m);
    }
    double a, b, tc;
    int rc = gb_te_stream_raw(s, t_query, m, te);
    if (rc == GB_OK)
        rc = gb_te_stream_line(s, &a, &b, &tc);
    gb_te_stream_destroy(s);
    if (rc != GB_OK)
        return rc;
    for (size_t j = 0; j < m; j++)
        te[j] -= a + b * (t_query[j] - tc);
    return GB_OK;
}
