/* The Campbell diagram of the LP model (docs/campbell.md): the natural frequencies
 * (gb_model_modes) at each speed's operating point over a worm speed range, the order
 * lines f = k rpm / 60 and the speeds where a line crosses a mode. The modes depend on
 * the torque only (the static mesh compression sets the tangent mesh stiffness); the
 * speed enters through the torque a run-up's laws pair with it. */
#include "model/model_internal.h"

#include "gearbench/error.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { DEFAULT_SPEEDS = 201, MAX_SPEEDS = 100000, MAX_ORDERS = 64, MAX_HARMONICS = 64 };

void gb_campbell_destroy(gb_campbell *c)
{
    if (c == NULL)
        return;
    free(c->rpm);
    free(c->torque_Nm);
    free(c->frequency_hz);
    free(c->damping_ratio);
    free(c->dof);
    free(c->lines);
    free(c->crossings);
    free(c);
}

/* The modes at torque T: the model with its load set to T (a shallow copy sharing the
 * read-only surface; the laws play no part in the statics and modes). */
static int modes_at(const gb_model *m, double T, gb_mode modes[GB_NDOF])
{
    gb_model c = *m;
    c.p.gear_torque_Nm = T;
    c.ext[7] = c.ch * c.cr * T;
    size_t n;
    return gb_model_modes(&c, modes, &n);
}

/* The torque at worm speed rpm: the torque law at the first law time the speed law
 * reaches rpm (the nearest point's time when it never does). */
static double torque_at(const gb_model *m, double rpm)
{
    if (m->torque_law == NULL)
        return m->p.gear_torque_Nm;
    const double *t, *v;
    size_t n = gb_law_points(m->speed_law, &t, &v);
    double when = t[0];
    int found = 0;
    for (size_t i = 0; i + 1 < n && !found; i++) {
        double a = v[i], b = v[i + 1];
        if ((rpm - a) * (rpm - b) <= 0.0) {
            when = a == b ? t[i] : t[i] + (rpm - a) / (b - a) * (t[i + 1] - t[i]);
            found = 1;
        }
    }
    if (!found) {
        double best = INFINITY;
        for (size_t i = 0; i < n; i++)
            if (fabs(v[i] - rpm) < best) {
                best = fabs(v[i] - rpm);
                when = t[i];
            }
    }
    return gb_law_value(m->torque_law, when);
}

static int check_options(const gb_model *m, const gb_campbell_options *o)
{
    if (!(o->rpm_min > 0.0) || !(o->rpm_max > o->rpm_min) || !(o->rpm_max <= 30000.0))
        return gb_error_set(GB_EINVAL, "speed range %g..%g rpm: need 0 < rpm_min < rpm_max <= "
                            "30000 rpm", o->rpm_min, o->rpm_max);
    if (o->n_speeds != 0 && (o->n_speeds < 2 || o->n_speeds > MAX_SPEEDS))
        return gb_error_set(GB_EINVAL, "%zu speeds: need 2 to %d", o->n_speeds, MAX_SPEEDS);
    if (o->harmonics < 0 || o->harmonics > MAX_HARMONICS)
        return gb_error_set(GB_EINVAL, "harmonics %d: need 0 to %d", o->harmonics, MAX_HARMONICS);
    if (o->n_orders > MAX_ORDERS || (o->n_orders > 0 && o->orders == NULL))
        return gb_error_set(GB_EINVAL, "%zu orders: at most %d", o->n_orders, MAX_ORDERS);
    for (size_t i = 0; i < o->n_orders; i++)
        if (!(o->orders[i] > 0.0 && o->orders[i] <= 1e4))
            return gb_error_set(GB_EINVAL, "order %g: need an order in (0, 10000] per worm "
                                "revolution", o->orders[i]);
    if (o->harmonics == 0 && o->n_orders == 0)
        return gb_error_set(GB_EINVAL, "no order lines: ask for mesh harmonics or orders");
    if (m->torque_law != NULL && m->speed_law == NULL)
        return gb_error_set(GB_EINVAL, "a torque law without a speed law gives no torque per "
                            "speed: give operation.speed_profile too, or a constant torque");
    return GB_OK;
}

static int add_crossing(gb_campbell *c, size_t *cap, size_t line, size_t mode, double rpm,
                        double T, const gb_mode *md)
{
    if (c->n_crossings == *cap) {
        size_t nc = *cap ? 2 * *cap : 16;
        gb_campbell_crossing *x = realloc(c->crossings, nc * sizeof *x);
        if (x == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        c->crossings = x;
        *cap = nc;
    }
    gb_campbell_crossing *x = &c->crossings[c->n_crossings++];
    memset(x, 0, sizeof *x);
    x->line = line;
    x->mode = mode;
    x->rpm = rpm;
    x->frequency_hz = c->lines[line].order * rpm / 60.0;
    x->damping_ratio = md->damping_ratio;
    x->torque_Nm = T;
    memcpy(x->dof, md->dof, sizeof x->dof);
    return GB_OK;
}

/* Line k against mode j between grid speeds a < b (g = k rpm / 60 - f_j changes sign):
 * bisection with the modes at each trial speed's torque. */
static int bisect(const gb_model *m, gb_campbell *c, size_t *cap, size_t line, size_t j, double a,
                  double b)
{
    const double k = c->lines[line].order;
    gb_mode md[GB_NDOF];
    int rc;
    if ((rc = modes_at(m, torque_at(m, a), md)) != GB_OK)
        return rc;
    double ga = k * a / 60.0 - md[j].frequency_hz;
    for (int it = 0; it < 200 && b - a > 1e-9 * b; it++) {
        double mid = 0.5 * (a + b);
        if ((rc = modes_at(m, torque_at(m, mid), md)) != GB_OK)
            return rc;
        double gm = k * mid / 60.0 - md[j].frequency_hz;
        if ((gm < 0.0) == (ga < 0.0)) {
            a = mid;
            ga = gm;
        } else {
            b = mid;
        }
    }
    double r = 0.5 * (a + b), T = torque_at(m, r);
    if ((rc = modes_at(m, T, md)) != GB_OK)
        return rc;
    return add_crossing(c, cap, line, j, r, T, &md[j]);
}

static int by_rpm(const void *pa, const void *pb)
{
    const gb_campbell_crossing *a = pa, *b = pb;
    if (a->rpm != b->rpm)
        return a->rpm < b->rpm ? -1 : 1;
    if (a->line != b->line)
        return a->line < b->line ? -1 : 1;
    return a->mode < b->mode ? -1 : (a->mode > b->mode);
}

static int crossings(const gb_model *m, gb_campbell *c)
{
    const size_t ns = c->n_speeds, nm = c->n_modes;
    size_t cap = 0;
    int rc = GB_OK;
    for (size_t l = 0; l < c->n_lines && rc == GB_OK; l++) {
        const double k = c->lines[l].order;
        for (size_t j = 0; j < nm && rc == GB_OK; j++) {
            if (!c->torque_varies) {
                /* closed form: k rpm / 60 = f */
                double r = 60.0 * c->frequency_hz[j] / k;
                if (r >= c->rpm[0] && r <= c->rpm[ns - 1]) {
                    gb_mode md = {.damping_ratio = c->damping_ratio[j]};
                    memcpy(md.dof, c->dof[j], sizeof md.dof);
                    rc = add_crossing(c, &cap, l, j, r, c->torque_Nm[0], &md);
                }
                continue;
            }
            for (size_t i = 0; i + 1 < ns && rc == GB_OK; i++) {
                double g0 = k * c->rpm[i] / 60.0 - c->frequency_hz[i * nm + j];
                double g1 = k * c->rpm[i + 1] / 60.0 - c->frequency_hz[(i + 1) * nm + j];
                if (g0 == 0.0) {
                    gb_mode md[GB_NDOF];
                    if ((rc = modes_at(m, c->torque_Nm[i], md)) == GB_OK)
                        rc = add_crossing(c, &cap, l, j, c->rpm[i], c->torque_Nm[i], &md[j]);
                } else if ((g0 < 0.0) != (g1 < 0.0) && g1 != 0.0) {
                    rc = bisect(m, c, &cap, l, j, c->rpm[i], c->rpm[i + 1]);
                } else if (g1 == 0.0 && i + 2 == ns) {
                    gb_mode md[GB_NDOF];
                    if ((rc = modes_at(m, c->torque_Nm[i + 1], md)) == GB_OK)
                        rc = add_crossing(c, &cap, l, j, c->rpm[i + 1], c->torque_Nm[i + 1], &md[j]);
                }
            }
        }
    }
    if (rc == GB_OK && c->n_crossings > 1)
        qsort(c->crossings, c->n_crossings, sizeof *c->crossings, by_rpm);
    return rc;
}

int gb_campbell_compute(const gb_model *m, const gb_campbell_options *opt, gb_campbell **out)
{
    if (out != NULL)
        *out = NULL;
    if (m == NULL || opt == NULL || out == NULL)
        return gb_error_set(GB_EINVAL, "gb_campbell_compute: NULL argument");
    int rc = check_options(m, opt);
    if (rc != GB_OK)
        return rc;
    gb_campbell *c = calloc(1, sizeof *c);
    if (c == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    const size_t ns = opt->n_speeds ? opt->n_speeds : DEFAULT_SPEEDS, nm = GB_NDOF;
    c->n_speeds = ns;
    c->n_modes = nm;
    c->n_lines = (size_t)opt->harmonics + opt->n_orders;
    c->rpm = malloc(ns * sizeof *c->rpm);
    c->torque_Nm = malloc(ns * sizeof *c->torque_Nm);
    c->frequency_hz = malloc(ns * nm * sizeof *c->frequency_hz);
    c->damping_ratio = malloc(ns * nm * sizeof *c->damping_ratio);
    c->dof = malloc(ns * nm * sizeof *c->dof);
    c->lines = malloc(c->n_lines * sizeof *c->lines);
    if (c->rpm == NULL || c->torque_Nm == NULL || c->frequency_hz == NULL ||
        c->damping_ratio == NULL || c->dof == NULL || c->lines == NULL) {
        gb_campbell_destroy(c);
        return gb_error_set(GB_ENOMEM, "out of memory for %zu speeds", ns);
    }
    for (int h = 1; h <= opt->harmonics; h++)
        c->lines[h - 1] = (gb_campbell_line){.order = (double)h * m->p.worm_starts, .harmonic = h};
    for (size_t i = 0; i < opt->n_orders; i++)
        c->lines[opt->harmonics + i] = (gb_campbell_line){.order = opt->orders[i], .harmonic = 0};
    c->torque_varies = m->torque_law != NULL;
    gb_mode md[GB_NDOF];
    for (size_t i = 0; i < ns; i++) {
        /* the ends exactly, evenly in between */
        c->rpm[i] = i + 1 == ns ? opt->rpm_max
                                : opt->rpm_min + (opt->rpm_max - opt->rpm_min) * (double)i / (double)(ns - 1);
        c->torque_Nm[i] = torque_at(m, c->rpm[i]);
        /* one operating point: the modes once */
        if (i == 0 || c->torque_varies) {
            if ((rc = modes_at(m, c->torque_Nm[i], md)) != GB_OK) {
                gb_campbell_destroy(c);
                return gb_error_prefix("at %g rpm, %g N m: ", c->rpm[i], c->torque_Nm[i]);
            }
        }
        for (size_t j = 0; j < nm; j++) {
            c->frequency_hz[i * nm + j] = md[j].frequency_hz;
            c->damping_ratio[i * nm + j] = md[j].damping_ratio;
            memcpy(c->dof[i * nm + j], md[j].dof, sizeof c->dof[0]);
        }
    }
    if ((rc = crossings(m, c)) != GB_OK) {
        gb_campbell_destroy(c);
        return rc;
    }
    *out = c;
    return GB_OK;
}
