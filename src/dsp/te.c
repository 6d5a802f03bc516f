/* Transmission error from two encoders (paper Eq. 22, docs/tach.md): both shaft angles from
 * their splines on the worm's angle grid, the kinematic part removed, a least-squares line
 * removed. Sign: the model's mesh compression delta (positive when the worm leads). */
#include "gearbench/tach.h"
#include "gearbench/geometry.h"
#include "gearbench/error.h"
#include "tach_internal.h"

#include <math.h>

double gb_te_lead_angle(const gb_te_geometry *g)
{
    if (isnan(g->lead_angle_rad) || g->lead_angle_rad == 0.0)
        return gb_worm_lead_angle(g->worm_starts, g->gear_teeth, g->worm_radius_m, g->gear_radius_m);
    return g->lead_angle_rad;
}

int gb_te_compute(const gb_tach *worm, const gb_tach *gear, const gb_te_geometry *geom,
                  const double *t_query, size_t m, double *te)
{
    if (worm == NULL || gear == NULL || geom == NULL || (m > 0 && (t_query == NULL || te == NULL)))
        return gb_error_set(GB_EINVAL, "gb_te_compute: NULL argument");
    const gb_te_geometry *g = geom;
    if (!(g->pressure_angle_rad > 0.0 && g->pressure_angle_rad < 0.5 * M_PI))
        return gb_error_set(GB_EINVAL, "pressure angle must be in (0, 90) deg, not %g deg",
                            g->pressure_angle_rad * 180.0 / M_PI);
    if (!(g->worm_radius_m > 0.0) || !isfinite(g->worm_radius_m) || !(g->gear_radius_m > 0.0) ||
        !isfinite(g->gear_radius_m))
        return gb_error_set(GB_EINVAL, "worm and gear radii must be > 0 (%g m, %g m)",
                            g->worm_radius_m, g->gear_radius_m);
    if (g->worm_starts < 1 || g->gear_teeth < 1)
        return gb_error_set(GB_EINVAL, "worm starts and gear teeth must be >= 1 (%d, %d)",
                            g->worm_starts, g->gear_teeth);
    const double ratio = (double)g->worm_starts / (double)g->gear_teeth;   /* Z_w / Z_g */
    const double lambda = gb_te_lead_angle(g);
    if (!(lambda > 0.0 && lambda < 0.5 * M_PI))
        return gb_error_set(GB_EINVAL, "lead angle must be in (0, 90) deg, not %g deg",
                            lambda * 180.0 / M_PI);
    if (m < 2)
        return gb_error_set(GB_EINVAL, "the transmission error needs at least 2 times, not %zu", m);
    const gb_shaft_angle *sw = gb_tach_shaft_angle(worm), *sg = gb_tach_shaft_angle(gear);
    double w0, w1, g0, g1;
    gb_shaft_angle_range(sw, &w0, &w1, NULL, NULL);
    gb_shaft_angle_range(sg, &g0, &g1, NULL, NULL);
    const double lo = fmax(w0, g0), hi = fmin(w1, g1);
    for (size_t j = 0; j < m; j++)
        if (!(t_query[j] >= lo && t_query[j] <= hi))
            return gb_error_set(GB_EDATA, "t = %.6f s is outside the edges of the %s tach "
                                "[%.6f, %.6f] s", t_query[j],
                                (t_query[j] < w0 || t_query[j] > w1) ? "worm" : "gear",
                                (t_query[j] < w0 || t_query[j] > w1) ? w0 : g0,
                                (t_query[j] < w0 || t_query[j] > w1) ? w1 : g1);
    /* C2 R_g (theta_w Z_w/Z_g - theta_g): the gear's lag behind the kinematic position on
     * its base circle, projected on the line of action (Eq. 22 minus its kinematic part) */
    const double c2rg = cos(g->pressure_angle_rad) * cos(lambda) * g->gear_radius_m;
    const double tc = t_query[0];   /* centre the time axis for a well-conditioned fit */
    double st = 0.0, stt = 0.0, sy = 0.0, sty = 0.0;
    /* the grid ascends: each spline walked, not searched */
    gb_shaft_angle_walk ww = { 0, 0, 0.0, 0.0 }, wg = { 0, 0, 0.0, 0.0 };
    for (size_t j = 0; j < m; j++) {
        double t = t_query[j];
        double v = c2rg * (ratio * gb_shaft_angle_at_walk(sw, t, &ww) -
                           gb_shaft_angle_at_walk(sg, t, &wg));
        te[j] = v;
        double u = t - tc;
        st += u;
        stt += u * u;
        sy += v;
        sty += u * v;
    }
    const double dm = (double)m;
    double den = dm * stt - st * st;
    double b = den > 0.0 ? (dm * sty - st * sy) / den : 0.0;
    double a = (sy - b * st) / dm;
    for (size_t j = 0; j < m; j++)
        te[j] -= a + b * (t_query[j] - tc);
    return GB_OK;
}
