/* Missing and extra pulses (docs/tach.md "The pulse check") against the speed
 * law of the neighbours: each interval is measured in pulses by a locally linear speed
 * omega(t) fitted, robustly, to the 16 intervals around it (omega = 1 / interval at the
 * interval's midpoint, exact for a constant acceleration), so that a run-up from near
 * standstill is regular while a missing pulse (about 2 pulses) or a glitch (a fraction
 * of one) is not. A repair keeps, among the candidate edges of an irregular stretch,
 * the ones closest to the times the speed law predicts, and inserts the predicted
 * times that no candidate is near. Repair or refuse, never average over them: an
 * averaged-over missing pulse is a 2x speed error in one IAS interval and a 1/ppr
 * revolution slip of the angle grid.
 * With the wheel's ppr (gb_pulses_check_wheel), an irregular interval that holds the
 * same pulses as the same line one revolution earlier or later is the wheel's own
 * line spacing, and a repair next to such lines is predicted from them. */
#include "gearbench/tach.h"
#include "gearbench/error.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { NEIGHBOURS = 8, FIT_MAX = 2 * NEIGHBOURS };   /* on each side; points of one fit */

/* omega(t) = c0 + c1 (t - tc), pulses per second */
typedef struct law {
    double tc, c0, c1;
} law;

enum { CERTIFY = 3 };   /* neighbours on each side that can certify an interval */
enum { REACH_REVS = 2 }; /* a wheel's line is compared with the same line up to 2 revolutions away */
enum { ALIGN = 3 };      /* ... within 3 edges of ppr away (faults between shift the numbering) */
enum { WIN = 1 };        /* ... with its neighbour on each side */
static const int shifts_of[2 * ALIGN + 1] = { 0, -1, 1, -2, 2, -3, 3 };

static double law_speed(const law *L, double t) { return L->c0 + L->c1 * (t - L->tc); }

/* pulses of the law in [a, b] */
static double law_pulses(const law *L, double a, double b)
{
    double ua = a - L->tc, ub = b - L->tc;
    return L->c0 * (b - a) + 0.5 * L->c1 * (ub - ua) * (ub + ua);
}

/* the time tau with law_pulses(a, tau) = s (s > 0 forwards, s < 0 backwards); NAN
 * when the law stops before (its speed falls to zero) */
static double law_time(const law *L, double a, double s)
{
    double wa = law_speed(L, a);
    /* 0.5 c1 v^2 + wa v - s = 0, v = tau - a, the root that starts at v = s / wa */
    double disc = wa * wa + 2.0 * L->c1 * s;
    if (!(wa > 0.0) || disc < 0.0)
        return NAN;
    return a + 2.0 * s / (wa + sqrt(disc));
}

static void sort_small(double *buf, size_t m)
{
    for (size_t a = 1; a < m; a++) {
        double v = buf[a];
        size_t b = a;
        for (; b > 0 && buf[b - 1] > v; b--)
            buf[b] = buf[b - 1];
        buf[b] = v;
    }
}

static double median_small(const double *v, size_t m)
{
    double buf[FIT_MAX];
    memcpy(buf, v, m * sizeof *buf);
    sort_small(buf, m);
    return m % 2 ? buf[m / 2] : 0.5 * (buf[m / 2 - 1] + buf[m / 2]);
}

/* The speed law at tc from the intervals j in [j0, j1) (at most FIT_MAX of them) but
 * those in [s0, s1), interval j holding g[j] pulses (a wheel's line; g NULL: 1): a resistant line (through the medians of the earlier and the later
 * half of the points, offset by the median residual; it ignores up to a quarter of the
 * points however far off they are), then least squares over the points within
 * tol / 2 of it. With fewer than 4 points the law is constant (their median). 0 when
 * there is no point. */
static size_t law_fit(const double *t, const double *g, size_t j0, size_t j1, size_t s0, size_t s1,
                      double tc, double tol, law *L)
{
    double m[FIT_MAX], w[FIT_MAX], r[FIT_MAX];
    size_t k = 0;
    for (size_t j = j0; j < j1 && k < FIT_MAX; j++) {
        if (j >= s0 && j < s1)
            continue;
        m[k] = 0.5 * (t[j] + t[j + 1]) - tc;
        w[k] = (g != NULL ? g[j] : 1.0) / (t[j + 1] - t[j]);
        k++;
    }
    L->tc = tc;
    L->c1 = 0.0;
    if (k == 0)
        return 0;
    if (k < 4) {
        L->c0 = median_small(w, k);
        return k;
    }
    size_t h = k / 2;
    double mA = median_small(m, h), wA = median_small(w, h);
    double mB = median_small(m + h, k - h), wB = median_small(w + h, k - h);
    L->c1 = mB != mA ? (wB - wA) / (mB - mA) : 0.0;
    for (size_t q = 0; q < k; q++)
        r[q] = w[q] - L->c1 * m[q];
    L->c0 = median_small(r, k);
    /* least squares over the inliers */
    double s = 0.0, sm = 0.0, sw = 0.0, smm = 0.0, smw = 0.0;
    for (size_t q = 0; q < k; q++) {
        double pred = L->c0 + L->c1 * m[q];
        if (!(pred > 0.0) || fabs(w[q] / pred - 1.0) > 0.5 * tol)
            continue;
        s += 1.0;
        sm += m[q];
        sw += w[q];
        smm += m[q] * m[q];
        smw += m[q] * w[q];
    }
    if (s >= 3.0) {
        double den = s * smm - sm * sm;
        if (den > 1e-12 * s * smm) {
            L->c1 = (s * smw - sm * sw) / den;
            L->c0 = (sw - L->c1 * sm) / s;
        } else {
            L->c1 = 0.0;
            L->c0 = sw / s;
        }
    }
    return k;
}

/* the window of 2 NEIGHBOURS + 1 intervals centred on [i0, i1] (clipped to the
 * record, shifted inwards at its ends) */
static void fit_window(size_t nint, size_t i0, size_t i1, size_t *j0, size_t *j1)
{
    size_t lo = i0 > NEIGHBOURS ? i0 - NEIGHBOURS : 0;
    size_t hi = i1 + 1 + NEIGHBOURS < nint ? i1 + 1 + NEIGHBOURS : nint;
    size_t want = (i1 + 1 - i0) + 2 * NEIGHBOURS;
    while (hi - lo < want && (lo > 0 || hi < nint)) {
        if (hi < nint)
            hi++;
        if (hi - lo < want && lo > 0)
            lo--;
    }
    *j0 = lo;
    *j1 = hi;
}

void gb_pulse_report_clear(gb_pulse_report *report)
{
    if (report == NULL)
        return;
    free(report->repairs);
    *report = (gb_pulse_report){ .first_bad_time = NAN };
}

typedef struct region_result {
    size_t inserted, removed;
    int irregular;      /* neither missing nor extra */
    double pulses;      /* pulses of the stretch between the anchors (NAN: open end) */
    double misfit;      /* sum of the squared distances (pulses) of the kept candidates
                           from their predictions */
} region_result;

typedef struct work {
    const double *t;
    size_t n, nint;
    double tol;
    const double *P;           /* [nint] each interval in pulses of its neighbours' law, in
                                  its own line's pulses */
    const double *g;           /* [nint] the pulses each interval holds on the wheel: its
                                  line's share of the revolution (in mean spacings) where
                                  that line repeats a revolution away, else 1; NULL: an even
                                  wheel */
    size_t ppr;                /* >= 2 with g */
    unsigned char *keep;     /* [n] */
    double *ins;             /* inserted times, ascending */
    size_t n_ins, cap_ins;
} work;

static int push_insert(work *w, double tau)
{
    if (w->n_ins == w->cap_ins) {
        size_t nc = w->cap_ins ? 2 * w->cap_ins : 16;
        double *p = realloc(w->ins, nc * sizeof *p);
        if (p == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        w->ins = p;
        w->cap_ins = nc;
    }
    w->ins[w->n_ins++] = tau;
    return GB_OK;
}

/* Match the predicted times pred[np] (ascending) with the candidate edges c0..c1-1:
 * each prediction takes the nearest candidate within tol of a predicted interval;
 * the candidates no prediction takes are removed, the predictions no candidate is
 * near are inserted (only from `ins_from` on and up to `ins_to`: an open end does not
 * invent edges beyond the record). Counts only when `apply` is 0. */
static int match(work *w, const law *L, const double *pred, size_t np, size_t c0, size_t c1,
                 double ins_from, double ins_to, int apply, region_result *res)
{
    const double *t = w->t;
    unsigned char taken[4 * FIT_MAX];
    size_t nc = c1 - c0;
    unsigned char *tk = nc <= sizeof taken ? taken : calloc(nc, 1);
    if (tk == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    memset(tk, 0, nc);
    double *pending = NULL;
    size_t n_pending = 0;
    if (np > 0 && (pending = malloc(np * sizeof *pending)) == NULL) {
        if (tk != taken)
            free(tk);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    size_t c = c0;
    for (size_t q = 0; q < np; q++) {
        double tau = pred[q], sp = law_speed(L, tau);
        double reach = sp > 0.0 ? w->tol / sp : 0.0;
        while (c < c1 && t[c] < tau - reach)
            c++;
        size_t best = c1;
        double bd = INFINITY;
        for (size_t e = c; e < c1 && t[e] <= tau + reach; e++) {
            double dd = fabs(t[e] - tau);
            if (!tk[e - c0] && dd < bd) {
                bd = dd;
                best = e;
            }
        }
        if (best < c1) {
            tk[best - c0] = 1;
            res->misfit += (bd * sp) * (bd * sp);
        }
        else if (tau >= ins_from && tau <= ins_to)
            pending[n_pending++] = tau;
    }
    int rc = GB_OK;
    for (size_t e = c0; e < c1; e++) {
        if (tk[e - c0])
            continue;
        res->removed++;
        if (apply)
            w->keep[e] = 0;
    }
    res->inserted += n_pending;
    for (size_t q = 0; apply && q < n_pending && rc == GB_OK; q++)
        rc = push_insert(w, pending[q]);
    free(pending);
    if (tk != taken)
        free(tk);
    return rc;
}

/* The intervals i - WIN .. i + WIN have the shares of j - WIN .. j + WIN,
 * each within a fraction `tol` (all of them: a fault nearby, or another stretch of
 * the wheel, does not match). */
static int same_lines(const double *share, size_t nint, size_t i, long j, double tol)
{
    if (j < WIN || j + WIN >= (long)nint || i < WIN || i + WIN >= nint || j == (long)i)
        return 0;
    for (long q = -WIN; q <= WIN; q++)
        if (!(fabs(share[(long)i + q] / share[j + q] - 1.0) <= tol))
            return 0;
    return 1;
}

/* irregular (P counts the interval in its own line's pulses) */
static int flagged(const work *w, size_t j)
{
    return fabs(w->P[j] - 1.0) > w->tol;
}

/* The edges between anchors a and b predicted from the template edges u, u + 1, ...
 * (u: the edge of the other revolution that corresponds to a): the template's
 * intervals, in pulses of their own laws, summed until they hold the pulses the law L
 * puts between the anchors (within tol), scaled to end on b. 0 and pp[*np], or 1: no
 * such template there (it runs out, holds a fault, or never sums to those pulses). */
static int template_predict(const work *w, const law *L, size_t a, size_t b, size_t u, double *pp,
                            size_t cap, size_t *np)
{
    const double *t = w->t;
    const double total = law_pulses(L, t[a], t[b]);
    double cs[4 * FIT_MAX + 2];
    size_t best = 0;
    double bd = INFINITY, c = 0.0;
    *np = 0;
    cs[0] = 0.0;
    for (size_t k = 1; k <= cap + 1 && u + k - 1 < w->nint; k++) {
        const size_t j = u + k - 1;
        if (j >= a && j < b)
            return 1;   /* the template overlaps the stretch itself */
        if (flagged(w, j))
            break;
        c += w->P[j] * (w->g != NULL ? w->g[j] : 1.0);
        cs[k] = c;
        if (fabs(c - total) < bd) {
            bd = fabs(c - total);
            best = k;
        }
        if (c > total + 1.0)
            break;
    }
    if (best == 0 || bd > w->tol)
        return 1;
    const double scale = total / cs[best];
    for (size_t k = 1; k < best; k++) {
        double tau = law_time(L, t[a], scale * cs[k]);
        if (!isfinite(tau) || tau >= t[b])
            return 1;
        pp[(*np)++] = tau;
    }
    return 0;
}

/* a line of the wheel among the intervals [a, b) or the two on each side of them (a
 * fault that merges or splits lines leaves the lines next to it unmatched) */
static int holds_lines(const work *w, size_t a, size_t b)
{
    for (size_t j = a > 2 ? a - 2 : 0; w->g != NULL && j < b + 2 && j < w->nint; j++)
        if (w->g[j] != 1.0)
            return 1;
    return 0;
}

/* The stretch between anchors a and b predicted from the same lines one or two
 * revolutions earlier or later (aligned by up to ALIGN edges either way: the faults
 * between shift the numbering): the template that needs the fewest repairs, and not
 * both kinds, is applied (of equals, the one whose kept edges lie nearest its
 * predictions). No template: irregular. */
static int repair_from_lines(work *w, const law *L, size_t a, size_t b, int apply, region_result *res)
{
    double pp[4 * FIT_MAX];
    const size_t cap = sizeof pp / sizeof pp[0];
    size_t cand[2 * REACH_REVS * (2 * ALIGN + 1)], nc = 0;
    for (size_t k = 1; k <= REACH_REVS; k++)
        for (int dir = -1; dir <= 1; dir += 2)
            for (int sh = -ALIGN; sh <= ALIGN; sh++) {
                long u = (long)a + dir * (long)(k * w->ppr) + sh;
                if (u >= 0 && (size_t)u < w->nint && (dir < 0 ? (size_t)u < a : (size_t)u > b))
                    cand[nc++] = (size_t)u;
            }
    size_t best_u = SIZE_MAX, best_cost = SIZE_MAX;
    double best_misfit = INFINITY;
    for (size_t k = 0; k < nc; k++) {
        size_t np = 0;
        if (template_predict(w, L, a, b, cand[k], pp, cap, &np) != 0)
            continue;
        region_result trial = { .pulses = res->pulses };
        int rc = match(w, L, pp, np, a + 1, b, -INFINITY, INFINITY, 0, &trial);
        if (rc != GB_OK)
            return rc;
        if (trial.inserted > 0 && trial.removed > 0)
            continue;
        const size_t cost = trial.inserted + trial.removed;
        if (cost < best_cost || (cost == best_cost && trial.misfit < best_misfit)) {
            best_cost = cost;
            best_misfit = trial.misfit;
            best_u = cand[k];
        }
    }
    if (best_u == SIZE_MAX) {
        res->irregular = 1;
        return GB_OK;
    }
    size_t np = 0;
    template_predict(w, L, a, b, best_u, pp, cap, &np);
    return match(w, L, pp, np, a + 1, b, -INFINITY, INFINITY, apply, res);
}

/* The irregular stretch of intervals [r0, r1], between the anchor edges a and b (one
 * regular interval outside it on each side, when there is one). */
static int repair_region(work *w, size_t r0, size_t r1, size_t a, size_t b, int apply,
                         region_result *res)
{
    const double *t = w->t;
    const int open_start = r0 == 0, open_end = r1 + 1 == w->nint;
    memset(res, 0, sizeof *res);
    res->pulses = NAN;
    if (open_start && open_end) {
        res->irregular = 1;
        return GB_OK;
    }
    law L;
    size_t j0, j1;
    fit_window(w->nint, a, b - 1, &j0, &j1);
    if (law_fit(t, w->g, j0, j1, a, b, open_start ? t[b] : t[a], w->tol, &L) == 0 || !(L.c0 > 0.0)) {
        res->irregular = 1;
        return GB_OK;
    }
    double pred[4 * FIT_MAX];
    double *pp = pred;
    size_t np = 0, cap = sizeof pred / sizeof pred[0];
    int rc = GB_OK;
    if (!open_start && !open_end && w->ppr >= 2 && holds_lines(w, a, b)) {
        res->pulses = law_pulses(&L, t[a], t[b]);
        rc = repair_from_lines(w, &L, a, b, apply, res);
    } else if (!open_start && !open_end) {
        double P = law_pulses(&L, t[a], t[b]);
        res->pulses = P;
        double N = floor(P + 0.5);
        if (N < 1.0 || fabs(P - N) > w->tol || N > 1e6) {
            res->irregular = 1;
            return GB_OK;
        }
        size_t nn = (size_t)N;
        if (nn - 1 > cap && (pp = malloc((nn - 1) * sizeof *pp)) == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        /* the law scaled to put N whole pulses between the two anchors */
        double scale = P / N;
        for (size_t q = 1; q < nn; q++) {
            double tau = law_time(&L, t[a], scale * (double)q);
            if (!isfinite(tau) || tau >= t[b]) {
                res->irregular = 1;
                goto out;
            }
            pp[np++] = tau;
        }
        rc = match(w, &L, pp, np, a + 1, b, -INFINITY, INFINITY, apply, res);
    } else {
        /* an open end: the law from the anchor outwards, as far as the candidates go;
         * edges are inserted only between the anchor and the outermost candidate that
         * some prediction takes (nothing is invented beyond the record) */
        const size_t anchor = open_start ? b : a;
        const size_t c0 = open_start ? 0 : a + 1, c1 = open_start ? b : w->n;
        const double lim = open_start ? t[0] - w->tol / L.c0 : t[w->n - 1] + w->tol / L.c0;
        for (double q = 1.0;; q += 1.0) {
            double tau = law_time(&L, t[anchor], open_start ? -q : q);
            if (!isfinite(tau) || (open_start ? tau < lim : tau > lim))
                break;
            if (np == cap) {
                res->irregular = 1;   /* an implausible law: more than 64 pulses */
                goto out;
            }
            pp[np++] = tau;
        }
        if (open_start)
            for (size_t q = 0; q < np / 2; q++) {
                double v = pp[q];
                pp[q] = pp[np - 1 - q];
                pp[np - 1 - q] = v;
            }
        double outer = t[anchor];
        for (size_t q = 0; q < np; q++) {
            double reach = w->tol / law_speed(&L, pp[q]);
            for (size_t e = c0; e < c1; e++)
                if (fabs(t[e] - pp[q]) <= reach && (open_start ? t[e] < outer : t[e] > outer))
                    outer = t[e];
        }
        rc = match(w, &L, pp, np, c0, c1, open_start ? outer : -INFINITY,
                   open_start ? INFINITY : outer, apply, res);
    }
    /* dropping candidates and inserting edges in one stretch: an edge displaced, not
     * a glitch nor a dropout; no guess */
    if (rc == GB_OK && res->inserted > 0 && res->removed > 0)
        res->irregular = 1;
out:
    if (pp != pred)
        free(pp);
    return rc;
}

static int cmp_repair(const void *pa, const void *pb)
{
    const gb_pulse_repair *a = pa, *b = pb;
    return (a->time_s > b->time_s) - (a->time_s < b->time_s);
}

/* P[i]: interval i in pulses of its neighbours' speed law, in its own line's pulses
 * g[i] (g NULL: 1). An interval whose three neighbours on each side are all within
 * tol / 2 of one another and of it (each divided by its g) is one pulse by any law
 * those neighbours follow (a missing or extra pulse changes an interval by half or
 * more): it skips the fit, which is most of the check's time on a steady record
 * (0.75 us per edge). */
static void pulses_of_law(const double *t, const double *g, size_t nint, double tolerance, double *P)
{
    const double spread = 1.0 + 0.5 * tolerance;
    for (size_t i = 0; i < nint; i++) {
        if (i >= CERTIFY && i + CERTIFY < nint) {
            double lo = INFINITY, hi = 0.0;
            for (size_t j = i - CERTIFY; j <= i + CERTIFY; j++) {
                const double d = (t[j + 1] - t[j]) / (g != NULL ? g[j] : 1.0);
                lo = d < lo ? d : lo;
                hi = d > hi ? d : hi;
            }
            if (hi <= spread * lo) {
                P[i] = 1.0;
                continue;
            }
        }
        law L;
        size_t j0, j1;
        fit_window(nint, i, i, &j0, &j1);
        if (law_fit(t, g, j0, j1, i, i + 1, t[i], tolerance, &L) == 0)
            P[i] = 1.0;   /* a single interval: nothing to compare it with */
        else
            P[i] = law_pulses(&L, t[i], t[i + 1]) / (g != NULL ? g[i] : 1.0);
    }
}

/* How many of the uneven intervals odd[no] have the shares of the stretch L before
 * them (same_lines, exactly L: no fault between for most). */
static size_t repeats_at(const double *share, size_t nint, const size_t *odd, size_t no, size_t L, double tol)
{
    size_t hits = 0;
    for (size_t q = 0; q < no; q++)
        if (odd[q] >= L && same_lines(share, nint, odd[q], (long)odd[q] - (long)L, 0.5 * tol))
            hits++;
    return hits;
}

/* The lag within 10 % of ppr (ppr >= 10) at which the wheel's uneven lines (share off 1
 * by more than tol: odd[no]) repeat best, when that is not ppr, at least 3 of them
 * do, and at least 4 times as many as at ppr (faults between revolutions shift some by
 * an edge): the wheel has that many edges per revolution; 0 otherwise. */
static size_t wheel_lag(const double *share, size_t nint, const size_t *odd, size_t no, size_t ppr, double tol)
{
    if (ppr < 10 || no < 3)
        return 0;
    const size_t at_ppr = repeats_at(share, nint, odd, no, ppr, tol);
    size_t best = 0, best_hits = at_ppr;
    for (size_t L = ppr - ppr / 10; L <= ppr + ppr / 10 && L < nint; L++) {
        if (L == ppr)
            continue;
        size_t h = repeats_at(share, nint, odd, no, L, tol);
        if (h >= 3 && h > best_hits && h >= 4 * at_ppr) {
            best_hits = h;
            best = L;
        }
    }
    return best;
}

static int check(double **times, size_t *count, size_t ppr, gb_pulse_policy policy, double tolerance,
                 gb_pulse_report *report);

int gb_pulses_check(double **times, size_t *count, gb_pulse_policy policy,
                    double tolerance, gb_pulse_report *report)
{
    return check(times, count, 0, policy, tolerance, report);
}

int gb_pulses_check_wheel(double **times, size_t *count, int ppr, gb_pulse_policy policy,
                          double tolerance, gb_pulse_report *report)
{
    if (ppr < 0 || ppr > 10000000) {
        if (report != NULL)
            *report = (gb_pulse_report){ .first_bad_time = NAN };
        return gb_error_set(GB_EINVAL, "pulses per revolution must be in [0, 10000000], not %d", ppr);
    }
    return check(times, count, ppr >= 2 ? (size_t)ppr : 0, policy, tolerance, report);
}

/* What the sections of one check hand to each other. A section's GB_EDATA is a finding
 * (the report is filled); GB_ENOMEM is not. */
typedef struct check_run {
    work w;
    size_t ppr;
    gb_pulse_policy policy;
    double *P, *g, *share;
    long *partner_of;   /* [nint] the interval an accepted line matched, else -1 */
    size_t missing, extra, uneven;
    int first_kind;     /* 0 none, 1 missing, 2 extra */
    double first_t, first_P;
} check_run;

static int check_input(double **times, size_t *count, gb_pulse_policy policy, double tolerance)
{
    if (times == NULL || count == NULL || (*count > 0 && *times == NULL))
        return gb_error_set(GB_EINVAL, "gb_pulses_check: NULL argument");
    if (!(tolerance > 0.0 && tolerance < 0.5))
        return gb_error_set(GB_EINVAL, "pulse check tolerance must be in (0, 0.5), not %g", tolerance);
    if (policy != GB_PULSES_REFUSE && policy != GB_PULSES_REPAIR)
        return gb_error_set(GB_EINVAL, "unknown pulse policy %d", (int)policy);
    const double *t = *times;
    for (size_t i = 0; i < *count; i++) {
        if (!isfinite(t[i]))
            return gb_error_set(GB_EDATA, "edge time %zu is not finite", i);
        if (i > 0 && !(t[i] > t[i - 1]))
            return gb_error_set(GB_EDATA, "edge times are not increasing at edge %zu (t = %.9g s)",
                                i, t[i]);
    }
    return GB_OK;
}

/* A wheel's own lines: each interval's share of the revolution around it (in mean
 * spacings: ppr d / the time of the ppr intervals centred on it, which a fault changes
 * by one line only), kept as that line's pulses g when the same line one or two
 * revolutions away has the same share within tol / 2, and so have its WIN neighbours on
 * each side (the stretch matched within ALIGN edges of ppr away: faults between shift
 * the numbering); then every interval again in pulses of its neighbours' law, each
 * neighbour and itself counted in its own line's pulses. */
static int wheel_lines(check_run *c)
{
    const double *t = c->w.t, tolerance = c->w.tol;
    const size_t nint = c->w.nint, ppr = c->ppr;
    if ((c->g = malloc(nint * sizeof *c->g)) == NULL || (c->share = malloc(nint * sizeof *c->share)) == NULL ||
        (c->partner_of = malloc(nint * sizeof *c->partner_of)) == NULL)
        return gb_error_set(GB_ENOMEM, "out of memory");
    double *share = c->share, *g = c->g, *P = c->P;
    const size_t h = ppr / 2;
    for (size_t i = 0; i < nint; i++) {
        size_t lo = i > h ? i - h : 0;
        if (lo + ppr > nint)
            lo = nint - ppr;
        share[i] = (double)ppr * (t[i + 1] - t[i]) / (t[lo + ppr] - t[lo]);
    }
    size_t no = 0;
    for (size_t i = 0; i < nint; i++)
        no += fabs(share[i] - 1.0) > tolerance;
    size_t lag = 0;
    if (no >= 3) {
        size_t *odd = malloc(no * sizeof *odd);
        if (odd == NULL)
            return gb_error_set(GB_ENOMEM, "out of memory");
        for (size_t i = 0, q = 0; i < nint; i++)
            if (fabs(share[i] - 1.0) > tolerance)
                odd[q++] = i;
        lag = wheel_lag(share, nint, odd, no, ppr, tolerance);
        free(odd);
    }
    if (lag != 0) {
        size_t i0 = 0;
        while (i0 + 1 < nint && fabs(share[i0] - 1.0) <= tolerance)
            i0++;
        c->first_t = t[i0];
        return gb_error_set(GB_EDATA, "the code wheel's uneven lines repeat every %zu pulses, not every "
                            "%zu (the first at t = %.6f s): a wheel of %zu edges per revolution "
                            "(--ppr %zu)", lag, ppr, t[i0], lag, lag);
    }
    int any = 0;
    for (size_t i = 0; i < nint; i++) {
        g[i] = 1.0;
        c->partner_of[i] = -1;
        if (fabs(share[i] - 1.0) <= 0.5 * tolerance)
            continue;
        int same = 0;
        /* the exact partner first, in every direction and revolution, then shifted */
        for (int q = 0; q < 2 * ALIGN + 1 && !same; q++)
            for (size_t k = 1; k <= REACH_REVS && !same; k++)
                for (int dir = -1; dir <= 1 && !same; dir += 2) {
                    long j = (long)i + dir * (long)(k * ppr) + shifts_of[q];
                    /* the partner is kept for the check after the repairs only for
                     * the lines that need it: irregular by their neighbours' law */
                    if ((same = same_lines(share, nint, i, j, 0.5 * tolerance)) &&
                        fabs(P[i] - 1.0) > tolerance)
                        c->partner_of[i] = j;
                }
        if (same) {
            g[i] = share[i];
            any = 1;
            c->uneven += fabs(P[i] - 1.0) > tolerance;
        }
    }
    if (any) {
        pulses_of_law(t, g, nint, tolerance, P);
        c->w.g = g;
        c->w.ppr = ppr;
    }
    return GB_OK;
}

/* Every irregular stretch (irregular intervals less than two regular ones apart belong
 * together: their anchors would overlap) as missing or extra pulses, or refused. */
static int find_faults(check_run *c)
{
    work *w = &c->w;
    const double *t = w->t;
    const size_t nint = w->nint, n = w->n, ppr = c->ppr;
    const int apply = c->policy == GB_PULSES_REPAIR;
    for (size_t i = 0; i < nint; i++) {
        if (!flagged(w, i))
            continue;
        size_t r0 = i, r1 = i;
        for (;;) {
            size_t q = r1 + 1;
            while (q < nint && q <= r1 + 2 && !flagged(w, q))
                q++;
            if (q < nint && q <= r1 + 2) {
                r1 = q;
                continue;
            }
            break;
        }
        size_t a = r0 > 0 ? r0 - 1 : 0, b = r1 + 1 < nint ? r1 + 2 : n - 1;
        region_result res;
        int rc = repair_region(w, r0, r1, a, b, apply, &res);
        if (rc != GB_OK)
            return rc;
        if (res.irregular) {
            char hint[200] = "";
            if (ppr >= 2 && nint <= 2 * ppr)
                snprintf(hint, sizeof hint, "; a code wheel's uneven line is taken for one when it "
                         "repeats a revolution (%zu pulses) away, and this record holds fewer than two",
                         ppr);
            c->first_t = t[r0];
            return gb_error_set(GB_EDATA, "irregular pulse interval at t = %.6f s (it holds %.2f pulses "
                                "by its neighbours' speed law; tolerance %.2f) is neither a missing nor "
                                "an extra pulse: a speed change this fast needs a larger --tolerance F "
                                "(below 0.5), a noisy or AC-coupled signal another --threshold or "
                                "--hysteresis (docs/tach.md)%s", t[r0], c->P[r0], w->tol, hint);
        }
        if (res.inserted + res.removed == 0) {
            /* lines of the wheel whose partners a fault elsewhere misaligned: the
             * template found them all */
            for (size_t q = r0; q <= r1; q++)
                c->uneven++;
            i = r1;
            continue;
        }
        if (c->first_kind == 0) {
            c->first_kind = res.inserted > 0 ? 1 : 2;
            c->first_t = t[r0];
            c->first_P = c->P[r0];
        }
        c->missing += res.inserted;
        c->extra += res.removed;
        i = r1;
    }
    return GB_OK;
}

/* Every line taken for the wheel's must have, among the partners it matches, one the
 * faults found between account for (the same line comes back ppr edges later, per
 * revolution, once the repairs are applied); else a pulse is missing or extra where
 * the spacing does not show it (two short lines merged into one of about a mean
 * spacing, a long one split), or the ppr is wrong. With REFUSE and faults found, the
 * refusal comes first and the repair run checks this. */
static int check_wheel_partners(check_run *c)
{
    const work *w = &c->w;
    const double *t = w->t;
    const size_t nint = w->nint, ppr = c->ppr;
    const int apply = c->policy == GB_PULSES_REPAIR;
    for (size_t i = 0; w->g != NULL && i < nint && (apply || c->missing + c->extra == 0); i++) {
        if (w->g[i] == 1.0 || c->partner_of[i] < 0)
            continue;
        int consistent = 0;
        for (int q = 0; q < 2 * ALIGN + 1 && !consistent; q++)
            for (size_t k = 1; k <= REACH_REVS && !consistent; k++)
                for (int dir = -1; dir <= 1 && !consistent; dir += 2) {
                    const long j = (long)i + dir * (long)(k * ppr) + shifts_of[q];
                    if (!same_lines(c->share, nint, i, j, 0.5 * w->tol))
                        continue;
                    const size_t lo = (size_t)j < i ? (size_t)j : i, hi = (size_t)j < i ? i : (size_t)j;
                    long edges = (long)(hi - lo);
                    if (apply) {
                        for (size_t e = lo + 1; e <= hi; e++)
                            edges -= !w->keep[e];
                        for (size_t m = 0; m < w->n_ins; m++)
                            edges += w->ins[m] > t[lo] && w->ins[m] < t[hi];
                    }
                    consistent = edges == (long)(k * ppr);
                }
        if (!consistent) {
            const long j = c->partner_of[i];
            const size_t lo = (size_t)j < i ? (size_t)j : i, hi = (size_t)j < i ? i : (size_t)j;
            c->first_t = t[lo];
            return gb_error_set(GB_EDATA, "the code wheel's line at t = %.6f s comes back %zu edges later, "
                                "not %zu, and the %s between do not account for it: a pulse is missing or "
                                "extra there where the spacing does not show it (two short lines merged, a "
                                "long one split), or the ppr is wrong (docs/tach.md)", t[lo], hi - lo,
                                ((hi - lo + ppr / 2) / ppr) * ppr,
                                apply ? "pulses repaired" : "faults found (none)");
        }
    }
    return GB_OK;
}

/* The repaired edge list replaces *times; the repairs go to the report, in time order. */
static int apply_repairs(check_run *c, double **times, size_t *count, gb_pulse_report *report)
{
    const work *w = &c->w;
    const double *t = w->t;
    const size_t n = w->n;
    size_t nn = n - c->extra + c->missing;
    double *out = malloc(nn * sizeof *out);
    gb_pulse_repair *rep = malloc((c->missing + c->extra) * sizeof *rep);
    if (out == NULL || rep == NULL) {
        free(out);
        free(rep);
        return gb_error_set(GB_ENOMEM, "out of memory");
    }
    size_t o = 0, r = 0, q = 0;
    for (size_t e = 0; e < n; e++) {
        while (q < w->n_ins && w->ins[q] < t[e])
            out[o++] = w->ins[q++];
        if (w->keep[e])
            out[o++] = t[e];
        else
            rep[r++] = (gb_pulse_repair){ t[e], GB_PULSE_REMOVED };
    }
    while (q < w->n_ins)
        out[o++] = w->ins[q++];
    for (q = 0; q < w->n_ins; q++)
        rep[r++] = (gb_pulse_repair){ w->ins[q], GB_PULSE_INSERTED };
    qsort(rep, r, sizeof *rep, cmp_repair);
    free(*times);
    *times = out;
    *count = o;
    if (report != NULL) {
        report->repairs = rep;
        report->n_repairs = r;
    } else {
        free(rep);
    }
    return GB_OK;
}

/* The sections in order: input, each interval in pulses of its neighbours' speed law,
 * the wheel's own lines (ppr given), the faults, the wheel's partners, the refusal or
 * the repairs. */
static int check(double **times, size_t *count, size_t ppr, gb_pulse_policy policy, double tolerance,
                 gb_pulse_report *report)
{
    if (report != NULL)
        *report = (gb_pulse_report){ .first_bad_time = NAN };
    int rc = check_input(times, count, policy, tolerance);
    if (rc != GB_OK || *count < 3)
        return rc;
    const size_t n = *count, nint = n - 1;
    check_run c = { .w = { .t = *times, .n = n, .nint = nint, .tol = tolerance }, .ppr = ppr,
                    .policy = policy, .first_t = NAN, .first_P = NAN };
    c.P = malloc(nint * sizeof *c.P);
    c.w.keep = malloc(n);
    if (c.P == NULL || c.w.keep == NULL) {
        rc = gb_error_set(GB_ENOMEM, "out of memory");
        goto done;
    }
    memset(c.w.keep, 1, n);
    pulses_of_law(c.w.t, NULL, nint, tolerance, c.P);
    c.w.P = c.P;
    if (ppr >= 2 && nint >= ppr + 1)
        rc = wheel_lines(&c);
    if (rc == GB_OK)
        rc = find_faults(&c);
    if (rc == GB_OK)
        rc = check_wheel_partners(&c);
    if (rc == GB_OK && c.first_kind != 0 && policy == GB_PULSES_REFUSE)
        rc = gb_error_set(GB_EDATA, "%s pulse at t = %.6f s (the interval holds %.2f pulses by its "
                          "neighbours' speed law; tolerance %.2f); %zu missing and %zu extra in all: "
                          "repair them (--repair-pulses) or fix the signal (--threshold, --hysteresis; "
                          "docs/tach.md)", c.first_kind == 1 ? "missing" : "extra", c.first_t, c.first_P,
                          tolerance, c.missing, c.extra);
    else if (rc == GB_OK && c.first_kind != 0)
        rc = apply_repairs(&c, times, count, report);
    /* a finding (GB_OK, GB_EDATA) is reported; an allocation failure is not */
    if (report != NULL && (rc == GB_OK || rc == GB_EDATA)) {
        report->missing = c.missing;
        report->extra = c.extra;
        report->first_bad_time = c.first_t;
        report->uneven = c.uneven;
    }
done:
    free(c.partner_of);
    free(c.share);
    free(c.g);
    free(c.P);
    free(c.w.keep);
    free(c.w.ins);
    return rc;
}
