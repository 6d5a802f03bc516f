/* Do the paper's findings hold for this campaign (paper section 5.2.2 and 5.3, docs/model.md
 * "Friction")? Each is judged on the experiment and on the model with the numbers:
 *  1. the mesh-order Index_TSA rises with speed (Figs. 15-18);
 *  2. the y direction carries the largest index (Figs. 15, 16, 20);
 *  3. friction acts in x and not in z (Figs. 24-27, Table 8: the sliding direction
 *     s = C_R [cos lambda, C_H sin lambda, 0] has no z component). */
#include "gearbench/validate.h"
#include "gearbench/error.h"
#include "common/number_format.h"
#include "validate_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static void appendf(char *buf, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void appendf(char *buf, size_t cap, const char *fmt, ...)
{
    size_t used = strlen(buf);
    if (used + 1 >= cap)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + used, cap - used, fmt, ap);
    va_end(ap);
}

static const char *num(double v, char *buf, size_t n)
{
    return gb_number_sig(v, 3, buf, n);
}

/* 1. Index_TSA rises with speed: every speed series of every pair rises strictly. */
static void finding_speed(const gb_validation *v, gb_finding *f)
{
    const gb_campaign *c = v->campaign;
    f->id = "index_rises_with_speed";
    f->statement = "The mesh-order Index_TSA rises with the worm speed (paper Figs. 15-18).";
    for (int side = 0; side < 2; side++) {
        char *d = side ? f->num_detail : f->exp_detail;
        size_t total = 0, rising = 0, shown = 0;
        double worst = INFINITY;
        const char *worst_ch = NULL;
        double worst_t = NAN;
        char a[32], b[32];
        d[0] = '\0';
        for (size_t s = 0; s < v->n_series; s++) {
            const gb_series_result *sr = &v->series[s];
            if (sr->kind != GB_SERIES_SPEED)
                continue;
            for (size_t k = 0; k < c->n_pairs; k++) {
                const gb_series_pair *sp = &sr->pairs[k];
                const double *y = side ? sp->num : sp->exp;
                int r = side ? sp->trend.num_rising : sp->trend.exp_rising;
                total++;
                rising += r != 0;
                double ratio = y[sr->n - 1] / y[0];
                if (r && ratio < worst) {
                    worst = ratio;
                    worst_ch = side ? c->pairs[k].model : c->pairs[k].bench;
                    worst_t = sr->fixed;
                }
            }
        }
        gb_finding_verdict *verdict = side ? &f->num : &f->exp;
        if (total == 0) {
            *verdict = GB_FINDING_UNKNOWN;
            snprintf(d, sizeof f->exp_detail, "no torque was tested at two or more speeds");
            continue;
        }
        *verdict = rising == total ? GB_FINDING_HOLDS : GB_FINDING_FAILS;
        appendf(d, sizeof f->exp_detail, "%zu of %zu channel series rise with speed", rising, total);
        if (worst_ch != NULL)
            appendf(d, sizeof f->exp_detail, "; the smallest rise, lowest to highest speed, is a factor %s (%s at %s N m)",
                    num(worst, a, sizeof a), worst_ch, num(worst_t, b, sizeof b));
        if (rising < total) {
            appendf(d, sizeof f->exp_detail, "; not rising:");
            for (size_t s = 0; s < v->n_series; s++) {
                const gb_series_result *sr = &v->series[s];
                if (sr->kind != GB_SERIES_SPEED)
                    continue;
                for (size_t k = 0; k < c->n_pairs && shown < 6; k++) {
                    const gb_series_pair *sp = &sr->pairs[k];
                    int r = side ? sp->trend.num_rising : sp->trend.exp_rising;
                    if (r)
                        continue;
                    const double *yn = side ? sp->num_n : sp->exp_n;
                    appendf(d, sizeof f->exp_detail, "%s %s at %s N m (normalised", shown ? "," : "",
                            side ? c->pairs[k].model : c->pairs[k].bench, num(sr->fixed, a, sizeof a));
                    for (size_t i = 0; i < sr->n; i++)
                        appendf(d, sizeof f->exp_detail, " %s", num(yn[i], b, sizeof b));
                    appendf(d, sizeof f->exp_detail, ")");
                    shown++;
                }
            }
            if (shown < total - rising)
                appendf(d, sizeof f->exp_detail, ", ...");
        }
    }
}

/* the pair of body b in direction dir, or -1 */
static int find_pair(const gb_campaign *c, int body, char dir)
{
    for (size_t k = 0; k < c->n_pairs; k++)
        if (c->pairs[k].body == body && c->pairs[k].direction == dir)
            return (int)k;
    return -1;
}

/* 2. y carries the largest Index_TSA, per test and body. */
static void finding_y(const gb_validation *v, gb_finding *f)
{
    static const char *const bodies[2] = {"worm", "gear"};
    const gb_campaign *c = v->campaign;
    f->id = "y_largest";
    f->statement = "The y direction carries the largest Index_TSA (paper Figs. 15, 16 and 20).";
    for (int side = 0; side < 2; side++) {
        char *d = side ? f->num_detail : f->exp_detail;
        char a[32], b[32], e[32];
        size_t cases = 0, held = 0, shown = 0;
        double margin = INFINITY;
        const char *m_body = NULL, *m_test = NULL;
        d[0] = '\0';
        for (int body = 0; body < 2; body++) {
            int kx = find_pair(c, body, 'x'), ky = find_pair(c, body, 'y'), kz = find_pair(c, body, 'z');
            if (kx < 0 || ky < 0 || kz < 0)
                continue;
            for (size_t i = 0; i < v->n_tests; i++) {
                const gb_pair_result *p = v->tests[i].pairs;
                double x = side ? p[kx].index_num : p[kx].index_exp;
                double y = side ? p[ky].index_num : p[ky].index_exp;
                double z = side ? p[kz].index_num : p[kz].index_exp;
                cases++;
                double r = y / fmax(x, z);
                if (y > x && y > z) {
                    held++;
                    if (r < margin) {
                        margin = r;
                        m_body = bodies[body];
                        m_test = v->tests[i].test->name;
                    }
                }
            }
        }
        gb_finding_verdict *verdict = side ? &f->num : &f->exp;
        if (cases == 0) {
            *verdict = GB_FINDING_UNKNOWN;
            snprintf(d, sizeof f->exp_detail,
                     "no body has all three directions in [pairs] (bearing_BODY_x|y|z)");
            continue;
        }
        *verdict = held == cases ? GB_FINDING_HOLDS : GB_FINDING_FAILS;
        appendf(d, sizeof f->exp_detail, "y is the largest in %zu of %zu cases (test x body)", held, cases);
        if (m_body != NULL)
            appendf(d, sizeof f->exp_detail, "; the smallest margin y / max(x, z) is %s (%s, %s)",
                    num(margin, a, sizeof a), m_body, m_test);
        if (held < cases) {
            appendf(d, sizeof f->exp_detail, "; not:");
            for (int body = 0; body < 2; body++) {
                int kx = find_pair(c, body, 'x'), ky = find_pair(c, body, 'y'), kz = find_pair(c, body, 'z');
                if (kx < 0 || ky < 0 || kz < 0)
                    continue;
                for (size_t i = 0; i < v->n_tests && shown < 6; i++) {
                    const gb_pair_result *p = v->tests[i].pairs;
                    double x = side ? p[kx].index_num : p[kx].index_exp;
                    double y = side ? p[ky].index_num : p[ky].index_exp;
                    double z = side ? p[kz].index_num : p[kz].index_exp;
                    if (y > x && y > z)
                        continue;
                    appendf(d, sizeof f->exp_detail, "%s %s %s (x %s, y %s, z %s: %s largest)",
                            shown ? "," : "", bodies[body], v->tests[i].test->name,
                            num(x, a, sizeof a), num(y, b, sizeof b), num(z, e, sizeof e),
                            x >= z ? "x" : "z");
                    shown++;
                }
            }
            if (shown < cases - held)
                appendf(d, sizeof f->exp_detail, ", ...");
            if (side && c->params.normal_force == GB_NORMAL_ELASTIC && c->params.mu > 0.0)
                appendf(d, sizeof f->exp_detail,
                        ". The model has friction.normal_force = elastic: friction on the elastic "
                        "normal force carries its fluctuation into x (docs/model.md)");
        }
    }
}

/* 3. Friction acts in x and not in z: on the model from the force contributions; on a
 * bench the contributions cannot be separated. */
static void finding_friction(const gb_validation *v, gb_finding *f)
{
    static const char *const bodies[2] = {"worm", "gear"};
    const gb_campaign *c = v->campaign;
    f->id = "friction_x_not_z";
    f->statement = "Friction acts in x and not in z (paper section 5.3, Figs. 24-27).";
    char a[32], b[32], e[32], g[32];
    /* model */
    size_t cases = 0, in_x = 0, not_z = 0;
    double min_share = INFINITY, max_z = 0.0;
    const char *ms_body = NULL, *ms_test = NULL;
    double ms_fric = NAN, ms_mesh = NAN;
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_contributions *ct = &v->tests[i].contrib;
        for (int body = 0; body < 2; body++) {
            const gb_contrib_value *fx = &ct->value[body][GB_DIR_X][GB_CONTRIB_FRICTION];
            const gb_contrib_value *mx = &ct->value[body][GB_DIR_X][GB_CONTRIB_MESH];
            const gb_contrib_value *fz = &ct->value[body][GB_DIR_Z][GB_CONTRIB_FRICTION];
            cases++;
            /* acts: the mean friction force in x is at least 1 % of the mesh force there */
            double share = fabs(fx->mean) / fmax(fabs(mx->mean), 1e-300);
            int acts = share >= 0.01;
            /* not in z: nothing beyond rounding next to the x friction */
            double zmag = fmax(fabs(fz->mean), fabs(fz->harmonics));
            double xmag = fmax(fabs(fx->mean), fabs(fx->harmonics));
            int none_z = zmag <= 1e-9 * fmax(xmag, 1e-300) || (xmag == 0.0 && zmag == 0.0);
            in_x += acts;
            not_z += none_z;
            if (zmag > max_z)
                max_z = zmag;
            if (share < min_share) {
                min_share = share;
                ms_body = bodies[body];
                ms_test = v->tests[i].test->name;
                ms_fric = fx->mean;
                ms_mesh = mx->mean;
            }
        }
    }
    f->num = (cases > 0 && in_x == cases && not_z == cases) ? GB_FINDING_HOLDS : GB_FINDING_FAILS;
    if (cases == 0)
        f->num = GB_FINDING_UNKNOWN;
    const gb_contributions *c0 = v->n_tests ? &v->tests[0].contrib : NULL;
    snprintf(f->num_detail, sizeof f->num_detail,
             "mu = %s, normal force '%s'. Friction in x reaches at least %s of the mean mesh "
             "force in %zu of %zu cases (smallest: %s, %s: friction %s N vs mesh %s N); "
             "friction in z is zero in %zu of %zu cases (largest |z| %s N)",
             num(c->params.mu, a, sizeof a),
             c->params.normal_force == GB_NORMAL_ELASTIC ? "elastic" : "total", "1 %", in_x, cases,
             ms_body ? ms_body : "-", ms_test ? ms_test : "-", num(ms_fric, b, sizeof b),
             num(ms_mesh, e, sizeof e), not_z, cases, num(max_z, g, sizeof g));
    if (c0 != NULL)
        appendf(f->num_detail, sizeof f->num_detail,
                ". At %s: gear x friction mean %s N, its first three mesh harmonics %s N",
                v->tests[0].test->name,
                num(c0->value[GB_BODY_GEAR][GB_DIR_X][GB_CONTRIB_FRICTION].mean, a, sizeof a),
                num(c0->value[GB_BODY_GEAR][GB_DIR_X][GB_CONTRIB_FRICTION].harmonics, b, sizeof b));
    /* experiment: the sum of the forces only; show the x / y balance as a pointer */
    f->exp = GB_FINDING_UNKNOWN;
    int kx = find_pair(c, 0, 'x'), ky = find_pair(c, 0, 'y');
    if (kx < 0 || ky < 0) {
        kx = find_pair(c, 1, 'x');
        ky = find_pair(c, 1, 'y');
    }
    snprintf(f->exp_detail, sizeof f->exp_detail,
             "a bench measures the sum of all forces: the friction share cannot be separated");
    if (kx >= 0 && ky >= 0 && v->n_tests > 0) {
        double re = 0.0, rn = 0.0;
        for (size_t i = 0; i < v->n_tests; i++) {
            re += v->tests[i].pairs[kx].index_exp / v->tests[i].pairs[ky].index_exp;
            rn += v->tests[i].pairs[kx].index_num / v->tests[i].pairs[ky].index_num;
        }
        appendf(f->exp_detail, sizeof f->exp_detail,
                ". Indirect pointer: mean x / y Index_TSA ratio %s (%s / %s) against %s in the model",
                num(re / (double)v->n_tests, a, sizeof a), c->pairs[kx].bench, c->pairs[ky].bench,
                num(rn / (double)v->n_tests, b, sizeof b));
    }
}

int gb_validate_findings(gb_validation *v)
{
    memset(v->findings, 0, sizeof v->findings);
    finding_speed(v, &v->findings[0]);
    finding_y(v, &v->findings[1]);
    finding_friction(v, &v->findings[2]);
    return GB_OK;
}
