/* sweep.html: the page of plots of a parameter sweep (paper section 5.3): per varied
 * parameter, the mean (Fig. 28) and the sum of the first three mesh harmonics (Fig. 29)
 * of each force contribution per body and direction, the bearing forces' Index_TSA per
 * direction, efficiency and TE index, and tables of every point; for a sampled design
 * the uncertainty (docs/uncertainty.md): the factors, the bands, the Sobol' indices and
 * their bar charts. Built with report.h; deterministic (no clock), so merged shards give
 * the same page as one run. */
#include "gearbench/results.h"

#include "gearbench/error.h"
#include "gearbench/report.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int is_number(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (s[0] == '\0' || *end != '\0' || errno != 0 || !isfinite(v))
        return 0;
    *out = v;
    return 1;
}

/* The points of axis `a` with every other axis at its first value: pt[i] for value i
 * of the axis, NULL where the result does not hold that point (a shard) or it failed. */
static void slice(const gb_sweep_result *r, size_t a, const gb_sweep_point **pt, size_t n)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t na = gb_sweep_axis_count(g);
    for (size_t i = 0; i < n; i++)
        pt[i] = NULL;
    for (size_t j = 0; j < gb_sweep_result_count(r); j++) {
        const gb_sweep_point *p = gb_sweep_result_point(r, j);
        size_t idx[GB_SWEEP_MAX_AXES];
        if (gb_sweep_point_indices(g, p->index, idx) != GB_OK || p->status != GB_OK)
            continue;
        int others_first = 1;
        for (size_t b = 0; b < na; b++)
            if (b != a && idx[b] != 0)
                others_first = 0;
        if (others_first && idx[a] < n)
            pt[idx[a]] = p;
    }
}

typedef double (*getter)(const gb_contributions *c, int b, int d, int k);

static double get_mean(const gb_contributions *c, int b, int d, int k)
{
    return c->value[b][d][k].mean;
}

static double get_harm(const gb_contributions *c, int b, int d, int k)
{
    return c->value[b][d][k].harmonics;
}

static double get_index(const gb_contributions *c, int b, int d, int k)
{
    (void)k;
    return c->bearing_index[b][d];
}

/* A line chart over the axis: numeric x when every value is a number, else the values
 * as categories. */
static gb_chart *axis_chart(const gb_sweep *g, size_t a, const char *title, const char *ylabel,
                            double *x, int *numeric)
{
    size_t n = gb_sweep_axis_length(g, a);
    *numeric = 1;
    for (size_t i = 0; i < n; i++)
        if (!is_number(gb_sweep_axis_value(g, a, i), &x[i]))
            *numeric = 0;
    gb_chart *c = gb_chart_create(GB_CHART_LINE, title, gb_sweep_axis_key(g, a), ylabel);
    if (c == NULL)
        return NULL;
    if (!*numeric) {
        const char **labels = malloc(n * sizeof *labels);
        if (labels == NULL) {
            gb_chart_destroy(c);
            gb_error_set(GB_ENOMEM, "out of memory");
            return NULL;
        }
        for (size_t i = 0; i < n; i++)
            labels[i] = gb_sweep_axis_value(g, a, i);
        int rc = gb_chart_set_categories(c, labels, n);
        free(labels);
        if (rc != GB_OK) {
            gb_chart_destroy(c);
            return NULL;
        }
    }
    return c;
}

static int add_series(gb_chart *c, const char *name, const double *x, int numeric,
                      const double *y, size_t n, size_t style_index)
{
    gb_series_style st = gb_style_palette(style_index);
    st.marker = (gb_marker)(GB_MARKER_CIRCLE + style_index % 4);
    /* the mesh and viscous harmonics often coincide (the total normal force barely
     * fluctuates): a wide solid line under a dashed one keeps both visible */
    if (style_index == 0)
        st.line_width = 4.0;
    else if (style_index == 1)
        st.dash = GB_DASH_DASHED;
    return gb_chart_add_series(c, name, numeric ? x : NULL, y, n, &st);
}

/* A grid of one chart per (body, direction) with one series per contribution. */
static int contribution_grid(gb_report *rep, const gb_sweep_result *r, size_t a,
                             const gb_sweep_point **pt, getter get, const char *what,
                             const char *caption, const char *id_stem)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t n = gb_sweep_axis_length(g, a);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    int rc = GB_OK;
    char id[64];
    snprintf(id, sizeof id, "%s-%zu", id_stem, a + 1);
    if (x == NULL || y == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    if ((rc = gb_report_grid_begin(rep, id, 3, 0, 0, caption)) != GB_OK)
        goto done;
    for (int b = 0; b < GB_CONTRIB_BODIES && rc == GB_OK; b++)
        for (int d = 0; d < GB_CONTRIB_DIRS && rc == GB_OK; d++) {
            char title[96];
            snprintf(title, sizeof title, "%s, %s %s", what, gb_contrib_body_name(b),
                     gb_contrib_dir_name(d));
            int numeric;
            gb_chart *c = axis_chart(g, a, title, "force (N)", x, &numeric);
            if (c == NULL) {
                rc = gb_error_code();
                break;
            }
            for (int k = 0; k < GB_CONTRIB_KINDS && rc == GB_OK; k++) {
                for (size_t i = 0; i < n; i++)
                    y[i] = pt[i] != NULL ? get(&pt[i]->result, b, d, k) : NAN;
                rc = add_series(c, gb_contrib_kind_name(k), x, numeric, y, n, (size_t)k);
            }
            if (rc != GB_OK) {
                gb_chart_destroy(c);
                break;
            }
            rc = gb_report_add_chart(rep, c, NULL);
        }
    if (rc == GB_OK)
        rc = gb_report_grid_end(rep);
done:
    free(x);
    free(y);
    return rc;
}

/* Index_TSA per direction (worm and gear), then efficiency and TE index. */
static int index_grid(gb_report *rep, const gb_sweep_result *r, size_t a,
                      const gb_sweep_point **pt)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t n = gb_sweep_axis_length(g, a);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    int rc = GB_OK;
    char id[64];
    snprintf(id, sizeof id, "index-%zu", a + 1);
    if (x == NULL || y == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    rc = gb_report_grid_begin(rep, id, 3, 0, 0,
                              "Index_TSA (amplitude at the mesh order of the TSA over worm "
                              "revolutions) of the bearing forces per direction, and the "
                              "efficiency and TE index of each point.");
    for (int d = 0; d < GB_CONTRIB_DIRS && rc == GB_OK; d++) {
        char title[64];
        snprintf(title, sizeof title, "Index_TSA, %s", gb_contrib_dir_name(d));
        int numeric;
        gb_chart *c = axis_chart(g, a, title, "bearing force (N)", x, &numeric);
        if (c == NULL) {
            rc = gb_error_code();
            break;
        }
        for (int b = 0; b < GB_CONTRIB_BODIES && rc == GB_OK; b++) {
            for (size_t i = 0; i < n; i++)
                y[i] = pt[i] != NULL ? get_index(&pt[i]->result, b, d, 0) : NAN;
            char name[32];
            gb_contrib_bearing_name(b, d, name, sizeof name);
            rc = add_series(c, name, x, numeric, y, n, (size_t)b);
        }
        if (rc != GB_OK) {
            gb_chart_destroy(c);
            break;
        }
        rc = gb_report_add_chart(rep, c, NULL);
    }
    for (int which = 0; which < 2 && rc == GB_OK; which++) {
        const char *title = which == 0 ? "Efficiency (P_out / P_in)" : "Index_TSA, te";
        int numeric;
        gb_chart *c = axis_chart(g, a, title, which == 0 ? "efficiency" : "te (m)", x, &numeric);
        if (c == NULL) {
            rc = gb_error_code();
            break;
        }
        for (size_t i = 0; i < n; i++)
            y[i] = pt[i] == NULL ? NAN
                   : which == 0  ? pt[i]->result.efficiency
                                 : pt[i]->result.te_index;
        rc = add_series(c, which == 0 ? "efficiency" : "te", x, numeric, y, n, 2 + (size_t)which);
        if (rc == GB_OK && which == 1)
            rc = gb_chart_set_format(c, GB_AXIS_Y, GB_TICKS_SI, "m");
        if (rc != GB_OK) {
            gb_chart_destroy(c);
            break;
        }
        rc = gb_report_add_chart(rep, c, NULL);
    }
    if (rc == GB_OK)
        rc = gb_report_grid_end(rep);
done:
    free(x);
    free(y);
    return rc;
}

static const char *num(double v, char *buf, size_t n)
{
    return gb_format_number(v, 4, buf, n);
}

/* One row per point: the values, status, speed, efficiency, indices. */
static int points_table(gb_report *rep, const gb_sweep_result *r)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t na = gb_sweep_param_count(g);
    enum { FIXED = 11, MAXP = GB_SWEEP_MAX_FACTORS > GB_SWEEP_MAX_AXES ? GB_SWEEP_MAX_FACTORS
                                                                      : GB_SWEEP_MAX_AXES };
    const char *head[MAXP + FIXED + 1];
    size_t nc = 0;
    head[nc++] = "point";
    for (size_t a = 0; a < na; a++)
        head[nc++] = gb_sweep_param_key(g, a);
    static const char *const fixed[FIXED] = {
        "status", "mean rpm", "efficiency", "index worm x (N)", "index worm y (N)",
        "index worm z (N)", "index gear x (N)", "index gear y (N)", "index gear z (N)",
        "TE index (m)", "friction worm x mean (N)"};
    for (int i = 0; i < FIXED; i++)
        head[nc++] = fixed[i];
    int rc = gb_report_table_begin(rep, "points", gb_sweep_design_kind(g) == GB_SWEEP_GRID
                                   ? "Every point of the grid held by this result (index in the "
                                     "documented row-major order)."
                                   : "Every point of the design held by this result (its row in "
                                     "the design).", head, nc);
    char bufs[MAXP + FIXED + 1][48];
    const char *cells[MAXP + FIXED + 1];
    const char *classes[MAXP + FIXED + 1];
    for (size_t i = 0; i < gb_sweep_result_count(r) && rc == GB_OK; i++) {
        const gb_sweep_point *p = gb_sweep_result_point(r, i);
        const gb_contributions *c = &p->result;
        size_t k = 0;
        snprintf(bufs[k], sizeof bufs[k], "%zu", p->index);
        classes[k] = "num";
        cells[k] = bufs[k];
        k++;
        for (size_t a = 0; a < na; a++) {
            classes[k] = "num";
            if (gb_sweep_design_kind(g) == GB_SWEEP_GRID) {
                size_t idx[GB_SWEEP_MAX_AXES];
                gb_sweep_point_indices(g, p->index, idx);
                cells[k++] = gb_sweep_axis_value(g, a, idx[a]);
            } else {
                cells[k] = num(gb_sweep_point_value(g, p->index, a), bufs[k], sizeof bufs[k]);
                k++;
            }
        }
        int ok = p->status == GB_OK;
        classes[k] = ok ? "pass" : "fail";
        cells[k++] = ok ? "ok" : p->message;
        double v[FIXED - 1] = {c->mean_rpm, c->efficiency, c->bearing_index[0][0],
                               c->bearing_index[0][1], c->bearing_index[0][2],
                               c->bearing_index[1][0], c->bearing_index[1][1],
                               c->bearing_index[1][2], c->te_index,
                               c->value[GB_BODY_WORM][GB_DIR_X][GB_CONTRIB_FRICTION].mean};
        for (int j = 0; j < FIXED - 1; j++) {
            classes[k] = "num";
            cells[k] = ok ? num(v[j], bufs[k], sizeof bufs[k]) : NULL;
            k++;
        }
        rc = gb_report_table_row(rep, cells, classes);
    }
    if (rc == GB_OK)
        rc = gb_report_table_end(rep);
    return rc;
}

/* The contributions of every point, as the paper's Figs. 26-27 give them. */
static int contributions_table(gb_report *rep, const gb_sweep_result *r)
{
    static const char *const head[] = {"point", "body", "direction", "mesh mean (N)",
                                       "viscous mean (N)", "friction mean (N)",
                                       "mesh harmonics (N)", "viscous harmonics (N)",
                                       "friction harmonics (N)", "bearing mean (N)"};
    enum { NC = sizeof head / sizeof head[0] };
    int rc = gb_report_table_begin(rep, "contributions",
                                   "Mean and sum of the first three mesh harmonics of each "
                                   "contribution (paper Figs. 26-27) at every point.",
                                   head, NC);
    char bufs[NC][48];
    const char *cells[NC], *classes[NC];
    for (int j = 0; j < NC; j++)
        classes[j] = j == 1 || j == 2 ? NULL : "num";
    for (size_t i = 0; i < gb_sweep_result_count(r) && rc == GB_OK; i++) {
        const gb_sweep_point *p = gb_sweep_result_point(r, i);
        if (p->status != GB_OK)
            continue;
        for (int b = 0; b < GB_CONTRIB_BODIES && rc == GB_OK; b++)
            for (int d = 0; d < GB_CONTRIB_DIRS && rc == GB_OK; d++) {
                const gb_contributions *c = &p->result;
                snprintf(bufs[0], sizeof bufs[0], "%zu", p->index);
                cells[0] = bufs[0];
                cells[1] = gb_contrib_body_name(b);
                cells[2] = gb_contrib_dir_name(d);
                for (int k = 0; k < GB_CONTRIB_KINDS; k++) {
                    cells[3 + k] = num(c->value[b][d][k].mean, bufs[3 + k], sizeof bufs[0]);
                    cells[6 + k] = num(c->value[b][d][k].harmonics, bufs[6 + k], sizeof bufs[0]);
                }
                cells[9] = num(c->bearing_mean[b][d], bufs[9], sizeof bufs[0]);
                rc = gb_report_table_row(rep, cells, classes);
            }
    }
    if (rc == GB_OK)
        rc = gb_report_table_end(rep);
    return rc;
}

/* The page's subtitle (what varies) and footer. */
static int page_head(gb_report *rep, const gb_sweep *g)
{
    size_t na = gb_sweep_axis_count(g);
    char text[1024];
    int rc;
    size_t used = 0;
    text[0] = '\0';
    for (size_t a = 0; a < na && used < sizeof text; a++) {
        int w = snprintf(text + used, sizeof text - used, "%s%s over %zu values", a ? "; " : "",
                         gb_sweep_axis_key(g, a), gb_sweep_axis_length(g, a));
        used += w > 0 ? (size_t)w : 0;
    }
    if (gb_sweep_design_kind(g) != GB_SWEEP_GRID) {
        int w = snprintf(text, sizeof text, "%s of %zu samples (seed %llu, %zu points) over ",
                         gb_sweep_design_kind(g) == GB_SWEEP_LHS ? "Latin hypercube"
                                                                 : "Saltelli's design",
                         gb_sweep_samples(g), (unsigned long long)gb_sweep_seed(g),
                         gb_sweep_point_count(g));
        used = w > 0 ? (size_t)w : 0;
        for (size_t j = 0; j < gb_sweep_factor_count(g) && used < sizeof text; j++) {
            char spec[96];
            gb_dist_format(gb_sweep_factor_dist(g, j), spec, sizeof spec);
            w = snprintf(text + used, sizeof text - used, "%s%s ~ %s", j ? ", " : "",
                         gb_sweep_factor_key(g, j), spec);
            used += w > 0 ? (size_t)w : 0;
        }
    } else if (na == 0) {
        snprintf(text, sizeof text, "the base parameters alone (no --vary)");
    }
    if ((rc = gb_report_set_subtitle(rep, text)) != GB_OK)
        return rc;
    return gb_report_set_footer(rep, "gearbench " GB_VERSION, NULL);
}

/* The grid section: size, shard, the base values of the parameters that matter, what
 * a point computes, and how many failed. */
static int grid_section(gb_report *rep, const gb_sweep_result *r)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t shard, shards;
    gb_sweep_result_shard(r, &shard, &shards);
    char text[1024], val[GB_PATH_MAX];
    int rc;
    if ((rc = gb_report_section(rep, "grid", "Grid")) != GB_OK)
        return rc;
    snprintf(text, sizeof text, "%zu", gb_sweep_point_count(g));
    rc = gb_report_fact(rep, "points in the grid", text);
    snprintf(text, sizeof text, "%zu of %zu (point k belongs to shard (k mod %zu) + 1), "
             "%zu points held", shard, shards, shards, gb_sweep_result_count(r));
    if (rc == GB_OK)
        rc = gb_report_fact(rep, "shard", text);
    static const char *const shown[] = {"operation.worm_speed_rpm", "operation.gear_torque_Nm",
                                        "friction.mu", "friction.normal_force",
                                        "damping.alpha_per_s", "damping.beta_s",
                                        "simulation.duration_s", "simulation.integrator"};
    for (size_t i = 0; i < sizeof shown / sizeof shown[0] && rc == GB_OK; i++) {
        if (gb_params_format(gb_sweep_base(g), shown[i], val, sizeof val) != GB_OK)
            continue;
        int varied = 0;
        for (size_t a = 0; a < gb_sweep_param_count(g); a++)
            varied |= strcmp(gb_sweep_param_key(g, a), shown[i]) == 0;
        if (varied) {
            rc = gb_report_fact(rep, shown[i], "varied (below)");
            continue;
        }
        double v;
        if (is_number(val, &v)) {
            char nb[48];
            snprintf(text, sizeof text, "%s (base)", gb_format_number(v, 6, nb, sizeof nb));
        } else {
            snprintf(text, sizeof text, "%.900s (base)", val);
        }
        rc = gb_report_fact(rep, shown[i], text);
    }
    if (rc == GB_OK)
        rc = gb_report_paragraph(rep, "Each point is simulated and its force contributions "
                                 "(paper Table 8: meshing K q, viscous alpha M qdot + beta K "
                                 "qdot, friction mu N t) go through the same chain as the "
                                 "validation: TSA over worm revolutions, order spectrum. "
                                 "Mean = order 0; harmonics = sum of the amplitudes at orders "
                                 "Z_w, 2 Z_w and 3 Z_w. Forces are those the body applies to "
                                 "the mesh, damper and sliding contact: on average "
                                 "mesh + viscous + friction = -bearing.");
    size_t failed = 0;
    for (size_t i = 0; i < gb_sweep_result_count(r); i++)
        failed += gb_sweep_result_point(r, i)->status != GB_OK;
    if (rc == GB_OK && failed > 0) {
        snprintf(text, sizeof text, "%zu point(s) failed; they are gaps in the plots and listed "
                 "in the table with their error.", failed);
        rc = gb_report_note(rep, "warn", text);
    }
    return rc;
}

/* The section of axis a (others at their first value): the contributions' means and
 * harmonics, and the Index_TSA, vs its values. Nothing for an axis of one value. */
static int axis_section(gb_report *rep, const gb_sweep_result *r, size_t a)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t na = gb_sweep_axis_count(g);
    char text[1024];
    size_t n = gb_sweep_axis_length(g, a);
    if (n < 2)
        return GB_OK;
    const gb_sweep_point **pt = malloc(n * sizeof *pt);
    if (pt == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    slice(r, a, pt, n);
    char id[32], heading[160], cap[512];
    snprintf(id, sizeof id, "axis-%zu", a + 1);
    snprintf(heading, sizeof heading, "Varying %s", gb_sweep_axis_key(g, a));
    int rc = gb_report_section(rep, id, heading);
    if (rc == GB_OK && na > 1) {
        size_t used = 0;
        text[0] = '\0';
        for (size_t b = 0; b < na && used < sizeof text; b++) {
            if (b == a)
                continue;
            int w = snprintf(text + used, sizeof text - used, "%s%s = %s",
                             used ? ", " : "Other varied parameters at their first value: ",
                             gb_sweep_axis_key(g, b), gb_sweep_axis_value(g, b, 0));
            used += w > 0 ? (size_t)w : 0;
        }
        rc = gb_report_paragraph(rep, text);
    }
    if (rc == GB_OK) {
        snprintf(cap, sizeof cap, "Mean of each force contribution vs %s, per body and "
                 "direction (paper Fig. 28).", gb_sweep_axis_key(g, a));
        rc = contribution_grid(rep, r, a, pt, get_mean, "mean", cap, "mean");
    }
    if (rc == GB_OK) {
        snprintf(cap, sizeof cap, "Sum of the first three mesh harmonics of each force "
                 "contribution vs %s, per body and direction (paper Fig. 29).",
                 gb_sweep_axis_key(g, a));
        rc = contribution_grid(rep, r, a, pt, get_harm, "harmonics", cap, "harmonics");
    }
    if (rc == GB_OK)
        rc = index_grid(rep, r, a, pt);
    free(pt);
    return rc;
}

/* ---- a sampled design: bands and Sobol' indices (docs/uncertainty.md) ---------------- */

static int factors_table(gb_report *rep, const gb_sweep *g)
{
    static const char *const head[] = {"factor", "distribution", "mean", "sd", "lowest",
                                       "highest"};
    int rc = gb_report_table_begin(rep, "factors", "The sampled parameters (file units): a "
                                   "normal is truncated at 6 SD.", head, 6);
    char b[6][48];
    const char *cells[6], *classes[6] = {NULL, NULL, "num", "num", "num", "num"};
    for (size_t j = 0; j < gb_sweep_factor_count(g) && rc == GB_OK; j++) {
        const gb_dist *d = gb_sweep_factor_dist(g, j);
        double m, sd, lo, hi;
        gb_dist_moments(d, &m, &sd);
        gb_dist_support(d, &lo, &hi);
        snprintf(b[1], sizeof b[1], "%s(%s, %s)", d->kind == GB_DIST_NORMAL ? "normal" : "uniform",
                 num(d->a, b[2], sizeof b[2]), num(d->b, b[3], sizeof b[3]));
        cells[0] = gb_sweep_factor_key(g, j);
        cells[1] = b[1];
        cells[2] = num(m, b[2], sizeof b[2]);
        cells[3] = num(sd, b[3], sizeof b[3]);
        cells[4] = num(lo, b[4], sizeof b[4]);
        cells[5] = num(hi, b[5], sizeof b[5]);
        rc = gb_report_table_row(rep, cells, classes);
    }
    return rc == GB_OK ? gb_report_table_end(rep) : rc;
}

static int bands_table(gb_report *rep, const gb_sweep_uncertainty *u)
{
    static const char *const head[] = {"quantity", "unit", "n", "mean", "sd", "5 %", "50 %",
                                       "95 %"};
    int rc = gb_report_table_begin(rep, "bands", u->sobol
                                   ? "Percentile bands over the A and B rows of the design."
                                   : "Percentile bands over every point.", head, 8);
    char b[8][48];
    const char *cells[8], *classes[8] = {NULL, NULL, "num", "num", "num", "num", "num", "num"};
    for (size_t q = 0; q < GB_SWEEP_QUANTITIES && rc == GB_OK; q++) {
        const gb_sample_band *x = &u->q[q].band;
        cells[0] = gb_sweep_quantity_name(q);
        cells[1] = gb_sweep_quantity_unit(q);
        snprintf(b[2], sizeof b[2], "%zu", x->n);
        cells[2] = b[2];
        double v[5] = {x->mean, x->sd, x->p5, x->p50, x->p95};
        for (int k = 0; k < 5; k++)
            cells[3 + k] = num(v[k], b[3 + k], sizeof b[3 + k]);
        rc = gb_report_table_row(rep, cells, classes);
    }
    return rc == GB_OK ? gb_report_table_end(rep) : rc;
}

static int sobol_table(gb_report *rep, const gb_sweep *g, const gb_sweep_uncertainty *u)
{
    static const char *const head[] = {"quantity", "factor", "S_i", "S_i 95 %", "S_Ti",
                                       "S_Ti 95 %"};
    int rc = gb_report_table_begin(rep, "sobol", "First-order (S_i, Saltelli 2010) and total "
                                   "(S_Ti, Jansen 1999) Sobol' indices with 95 % percentile "
                                   "bootstrap intervals.", head, 6);
    char b[6][96], t1[48], t2[48];
    const char *cells[6], *classes[6] = {NULL, NULL, "num", "num", "num", "num"};
    for (size_t q = 0; q < GB_SWEEP_QUANTITIES && rc == GB_OK; q++) {
        const gb_sweep_uq_quantity *x = &u->q[q];
        for (size_t j = 0; j < u->n_factors && rc == GB_OK; j++) {
            cells[0] = gb_sweep_quantity_name(q);
            cells[1] = gb_sweep_factor_key(g, j);
            cells[2] = num(x->S[j], b[2], sizeof b[2]);
            snprintf(b[3], sizeof b[3], "[%s, %s]", num(x->S_lo[j], t1, sizeof t1),
                     num(x->S_hi[j], t2, sizeof t2));
            cells[3] = b[3];
            cells[4] = num(x->ST[j], b[4], sizeof b[4]);
            snprintf(b[5], sizeof b[5], "[%s, %s]", num(x->ST_lo[j], t1, sizeof t1),
                     num(x->ST_hi[j], t2, sizeof t2));
            cells[5] = b[5];
            rc = gb_report_table_row(rep, cells, classes);
        }
    }
    return rc == GB_OK ? gb_report_table_end(rep) : rc;
}

/* One bar chart per quantity: S_i and S_Ti per factor. */
static int sobol_charts(gb_report *rep, const gb_sweep *g, const gb_sweep_uncertainty *u)
{
    size_t d = u->n_factors;
    const char *labels[GB_SWEEP_MAX_FACTORS];
    for (size_t j = 0; j < d; j++)
        labels[j] = gb_sweep_factor_key(g, j);
    int rc = gb_report_grid_begin(rep, "sobol-bars", 2, 0, 0,
                                  "Sobol' indices per quantity: first-order S_i and total "
                                  "S_Ti of each sampled parameter.");
    for (size_t q = 0; q < GB_SWEEP_QUANTITIES && rc == GB_OK; q++) {
        gb_chart *c = gb_chart_create(GB_CHART_BARS, gb_sweep_quantity_name(q), "factor",
                                      "Sobol' index");
        if (c == NULL)
            return gb_error_code();
        double s[GB_SWEEP_MAX_FACTORS], t[GB_SWEEP_MAX_FACTORS];
        for (size_t j = 0; j < d; j++) {
            s[j] = u->q[q].S[j];
            t[j] = u->q[q].ST[j];
        }
        gb_series_style s0 = gb_style_palette(0), s1 = gb_style_palette(1);
        rc = gb_chart_set_categories(c, labels, d);
        if (rc == GB_OK)
            rc = gb_chart_add_series(c, "S_i", NULL, s, d, &s0);
        if (rc == GB_OK)
            rc = gb_chart_add_series(c, "S_Ti", NULL, t, d, &s1);
        if (rc != GB_OK) {
            gb_chart_destroy(c);
            return rc;
        }
        rc = gb_report_add_chart(rep, c, NULL);
    }
    return rc == GB_OK ? gb_report_grid_end(rep) : rc;
}

static int uncertainty_section(gb_report *rep, const gb_sweep_result *r)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    int rc = gb_report_section(rep, "uncertainty", "Uncertainty");
    if (rc == GB_OK)
        rc = factors_table(rep, g);
    size_t shard, shards;
    gb_sweep_result_shard(r, &shard, &shards);
    if (rc != GB_OK)
        return rc;
    if (shards != 1 || gb_sweep_result_count(r) != gb_sweep_point_count(g))
        return gb_report_note(rep, "info", "This result holds part of the design (a shard or a "
                              "checkpoint): the bands and indices come with the whole design, "
                              "after --merge.");
    gb_sweep_uncertainty *u = malloc(sizeof *u);
    if (u == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    rc = gb_sweep_uncertainty_compute(r, u);
    if (rc == GB_OK && u->failed > 0) {
        char text[160];
        snprintf(text, sizeof text, "%zu of %zu points failed and are left out of the bands "
                 "and indices.", u->failed, u->points);
        rc = gb_report_note(rep, "warn", text);
    }
    if (rc == GB_OK)
        rc = bands_table(rep, u);
    if (rc == GB_OK && u->sobol)
        rc = sobol_table(rep, g, u);
    if (rc == GB_OK && u->sobol)
        rc = sobol_charts(rep, g, u);
    free(u);
    return rc;
}

static int build(gb_report *rep, const gb_sweep_result *r)
{
    const gb_sweep *g = gb_sweep_result_grid(r);
    size_t na = gb_sweep_axis_count(g);
    int rc = page_head(rep, g);
    if (rc == GB_OK)
        rc = grid_section(rep, r);
    for (size_t a = 0; a < na && rc == GB_OK; a++)
        rc = axis_section(rep, r, a);
    if (rc == GB_OK && gb_sweep_design_kind(g) != GB_SWEEP_GRID)
        rc = uncertainty_section(rep, r);
    if (rc == GB_OK)
        rc = gb_report_section(rep, "points-table", "Points");
    if (rc == GB_OK)
        rc = points_table(rep, r);
    if (rc == GB_OK && gb_sweep_result_count(r) <= 50)
        rc = contributions_table(rep, r);
    return rc;
}

int gb_sweep_report_write(const gb_sweep_result *r, const char *path)
{
    if (r == NULL || path == NULL)
        return gb_error_set(GB_EINVAL, "sweep report: NULL argument");
    gb_report *rep = gb_report_create("gearbench sweep: force contributions and indices");
    if (rep == NULL)
        return gb_error_code();
    int rc = build(rep, r);
    if (rc == GB_OK)
        rc = gb_report_write(rep, path);
    gb_report_destroy(rep);
    return rc;
}
