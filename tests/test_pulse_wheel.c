/* A code wheel whose line spacing errors repeat every revolution (docs/tach.md, "Uneven
 * code wheels"): gb_pulses_check_wheel takes an irregular interval for the wheel's own
 * line when the same line one revolution away holds the same pulses, and still finds
 * and repairs the glitches and missing pulses, which do not repeat, next to true edges
 * and inside or beside the uneven lines. The wheel has the sizes of the real gear
 * encoder of Tobias-Degli/Gearbox data.mat (docs/real-recordings.md): four lines of
 * 0.48 of the mean spacing followed by one of 2.06, and a stretch of 1.35, 1.48, 0.65,
 * 1.42, 0.68; every other line 1 % rms off. The truth is the exact edge times of a
 * linear run-up (closed form) with 1e-4-interval timing jitter. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"

#include "gearbench/error.h"
#include "gearbench/tach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { PPR = 200, REVS = 6 };

/* the wheel: edge k of a revolution at share[k] of it (share[0] = 0) */
static double edge_share[PPR];
static double width[PPR];   /* interval k in mean spacings */

static void make_wheel(void)
{
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 11);
    for (int k = 0; k < PPR; k++)
        width[k] = 1.0 + 0.01 * gb_test_rng_normal(&rng);
    static const double c1[5] = { 0.48, 0.47, 0.46, 0.51, 2.06 };
    static const double c2[5] = { 1.35, 1.48, 0.65, 1.42, 0.68 };
    for (int k = 0; k < 5; k++) {
        width[40 + k] = c1[k];
        width[130 + k] = c2[k];
    }
    double sum = 0.0;
    for (int k = 0; k < PPR; k++)
        sum += width[k];
    double acc = 0.0;
    for (int k = 0; k < PPR; k++) {
        width[k] *= PPR / sum;
        edge_share[k] = acc / PPR;
        acc += width[k];
    }
}

/* a linear run-up of f0 + beta t rev/s */
static const double F0 = 40.0 / 60.0, BETA = 0.02;

static double time_of_rev(double c)
{
    return 2.0 * c / (F0 + sqrt(F0 * F0 + 2.0 * BETA * c));
}

/* the true edges of revs revolutions (from t > 0: revolution 0 starts at a quarter) */
static double *true_edges(size_t revs, size_t *n)
{
    gb_test_rng rng;
    gb_test_rng_seed(&rng, 5);
    *n = revs * PPR;
    double *t = malloc(*n * sizeof *t);
    assert_non_null(t);
    for (size_t i = 0; i < *n; i++) {
        double c = 0.25 + (double)(i / PPR) + edge_share[i % PPR];
        double dt = 1.0 / (PPR * (F0 + BETA * time_of_rev(c)));
        t[i] = time_of_rev(c) + 1e-4 * dt * gb_test_rng_normal(&rng);
    }
    return t;
}

/* the faults: glitches `frac` of interval i into it, missing edges i */
typedef struct fault {
    size_t i;       /* edge index (true numbering) */
    double frac;    /* > 0: a glitch at t[i] + frac (t[i+1] - t[i]); 0: edge i missing */
} fault;

static const fault FAULTS[] = {
    { 1 * PPR + 70, 0.15 },    /* a glitch next to a true edge, regular lines */
    { 1 * PPR + 41, 0.30 },    /* inside a 0.48 line */
    { 2 * PPR + 44, 0.10 },    /* inside the 2.06 line, next to its first edge */
    { 2 * PPR + 100, 0.0 },    /* a missing pulse, regular lines */
    { 3 * PPR + 40, 0.0 },     /* the edge that starts the 0.48 lines: 1 + 0.48 merged */
    { 3 * PPR + 132, 0.0 },    /* inside the 1.35 1.48 0.65 stretch: 1.48 + 0.65 merged */
    { 4 * PPR + 135, 0.85 },   /* a glitch just before the edge after the 0.68 line */
};
enum { N_FAULTS = sizeof FAULTS / sizeof FAULTS[0] };

/* the record with the faults; glitch and missing times into gl[], ms[] */
static double *faulty(const double *t, size_t n, size_t *m, double *gl, size_t *ngl, double *ms, size_t *nms)
{
    double *out = malloc((n + N_FAULTS) * sizeof *out);
    assert_non_null(out);
    *m = 0;
    *ngl = *nms = 0;
    for (size_t i = 0; i < n; i++) {
        int drop = 0;
        for (size_t f = 0; f < N_FAULTS; f++)
            if (FAULTS[f].i == i && FAULTS[f].frac == 0.0)
                drop = 1;
        if (drop)
            ms[(*nms)++] = t[i];
        else
            out[(*m)++] = t[i];
        for (size_t f = 0; f < N_FAULTS; f++)
            if (FAULTS[f].i == i && FAULTS[f].frac > 0.0) {
                double g = t[i] + FAULTS[f].frac * (t[i + 1] - t[i]);
                out[(*m)++] = g;
                gl[(*ngl)++] = g;
            }
    }
    return out;
}

static size_t uneven_intervals(size_t revs)
{
    /* the lines off by more than the tolerance, in every revolution */
    size_t k = 0;
    for (int j = 0; j < PPR; j++)
        k += fabs(width[j] - 1.0) > 0.35;
    return k * revs;
}

static void clean_wheel_passes(void **state)
{
    (void)state;
    size_t n;
    double *t = true_edges(REVS, &n);
    /* without the wheel, its lines are refused as irregular */
    double *c = malloc(n * sizeof *c);
    memcpy(c, t, n * sizeof *c);
    size_t m = n;
    gb_pulse_report rep;
    assert_int_equal(gb_pulses_check(&c, &m, GB_PULSES_REFUSE, 0.35, &rep), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "is neither a missing nor an extra pulse"));
    /* with it, every line is one */
    assert_int_equal(gb_pulses_check_wheel(&c, &m, PPR, GB_PULSES_REFUSE, 0.35, &rep), GB_OK);
    assert_int_equal(m, n);
    assert_int_equal(rep.missing + rep.extra, 0);
    /* the intervals off by more than the tolerance: 4 + 1 + 3 lines (0.65 and 0.68 are
     * within it) in each of the 6 revolutions */
    assert_int_equal(rep.uneven, uneven_intervals(REVS));
    assert_int_equal(rep.uneven, 8 * REVS);
    gb_pulse_report_clear(&rep);
    free(c);
    free(t);
}

static void faults_are_repaired_next_to_true_edges(void **state)
{
    (void)state;
    size_t n, m, ngl, nms;
    double *t = true_edges(REVS, &n);
    double gl[N_FAULTS], ms[N_FAULTS];
    double *f = faulty(t, n, &m, gl, &ngl, ms, &nms);
    /* refused with the counts */
    size_t m2 = m;
    gb_pulse_report rep;
    assert_int_equal(gb_pulses_check_wheel(&f, &m2, PPR, GB_PULSES_REFUSE, 0.35, &rep), GB_EDATA);
    char want[200];
    snprintf(want, sizeof want, "%zu missing and %zu extra in all", nms, ngl);
    if (strstr(gb_error_message(), want) == NULL)
        fail_msg("refusal: %s (wanted '%s')", gb_error_message(), want);
    assert_int_equal(rep.missing, nms);
    assert_int_equal(rep.extra, ngl);
    /* repaired: the true edges, the glitches removed, the missing ones put back */
    assert_int_equal(gb_pulses_check_wheel(&f, &m2, PPR, GB_PULSES_REPAIR, 0.35, &rep), GB_OK);
    assert_int_equal(m2, n);
    assert_int_equal(rep.n_repairs, nms + ngl);
    double worst_ins = 0.0;
    for (size_t i = 0; i < n; i++) {
        double dt = (i + 1 < n ? t[i + 1] - t[i] : t[i] - t[i - 1]) / width[i % PPR];   /* one mean spacing */
        double e = fabs(f[i] - t[i]) / dt;
        int inserted = 0;
        for (size_t q = 0; q < nms; q++)
            inserted |= ms[q] == t[i];
        if (inserted) {
            worst_ins = e > worst_ins ? e : worst_ins;
            /* predicted from the same lines a revolution away, scaled by the law */
            if (e > 0.02)
                fail_msg("inserted edge %zu at %.9f s, true %.9f s: %.4f of a spacing", i, f[i], t[i], e);
        } else if (f[i] != t[i]) {
            fail_msg("edge %zu: %.9f s, true %.9f s (a true edge was moved or dropped)", i, f[i], t[i]);
        }
    }
    print_message("inserted edges within %.2e of a mean spacing of the true ones\n", worst_ins);
    for (size_t r = 0; r < rep.n_repairs; r++) {
        int found = 0;
        if (rep.repairs[r].kind == GB_PULSE_REMOVED)
            for (size_t q = 0; q < ngl; q++)
                found |= rep.repairs[r].time_s == gl[q];
        else
            for (size_t q = 0; q < nms; q++)
                found |= fabs(rep.repairs[r].time_s - ms[q]) < 1e-3;
        if (!found)
            fail_msg("repair %zu at %.9f s is no fault", r, rep.repairs[r].time_s);
    }
    assert_true(rep.uneven > 0);
    gb_pulse_report_clear(&rep);
    /* through the tach: the same repairs with the tach's ppr */
    double *g = faulty(t, n, &m, gl, &ngl, ms, &nms);
    gb_tach_options o;
    gb_tach_options_init(&o, PPR);
    o.policy = GB_PULSES_REPAIR;
    gb_tach *tach = gb_tach_from_edges(g, m, &o);
    if (tach == NULL)
        fail_msg("tach: %s", gb_error_message());
    assert_int_equal(gb_tach_edge_count(tach), n);
    assert_int_equal(gb_tach_report(tach)->missing, nms);
    assert_int_equal(gb_tach_report(tach)->extra, ngl);
    gb_tach_destroy(tach);
    free(g);
    free(f);
    free(t);
}

static void wrong_ppr_and_short_records_are_refused_clearly(void **state)
{
    (void)state;
    size_t n;
    double *t = true_edges(REVS, &n);
    size_t m = n;
    gb_pulse_report rep;
    /* the lines repeat every 200 edges: a ppr of 201 or 190 is named wrong */
    assert_int_equal(gb_pulses_check_wheel(&t, &m, 201, GB_PULSES_REFUSE, 0.35, &rep), GB_EDATA);
    if (strstr(gb_error_message(), "the code wheel's uneven lines repeat every 200 pulses, not every 201 "
                                   ) == NULL || strstr(gb_error_message(), "a wheel of 200 edges per revolution (--ppr 200)") == NULL)
        fail_msg("%s", gb_error_message());
    assert_int_equal(gb_pulses_check_wheel(&t, &m, 190, GB_PULSES_REFUSE, 0.35, &rep), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "(--ppr 200)"));
    /* 1.5 revolutions: the lines of the half seen once cannot be told from faults */
    m = PPR + PPR / 2;
    int rc15 = gb_pulses_check_wheel(&t, &m, PPR, GB_PULSES_REFUSE, 0.35, &rep);
    if (rc15 == GB_OK)
        fail_msg("1.5 revolutions passed: uneven %zu missing %zu extra %zu", rep.uneven, rep.missing, rep.extra);
    if (strstr(gb_error_message(), "repeats a revolution (200 pulses) away, and this record holds fewer "
                                   "than two") == NULL)
        fail_msg("%s", gb_error_message());
    /* 2.2 revolutions: every line is seen twice */
    m = 2 * PPR + PPR / 5 + 45;
    assert_int_equal(gb_pulses_check_wheel(&t, &m, PPR, GB_PULSES_REFUSE, 0.35, &rep), GB_OK);
    /* bad ppr */
    m = n;
    assert_int_equal(gb_pulses_check_wheel(&t, &m, -1, GB_PULSES_REFUSE, 0.35, &rep), GB_EINVAL);
    /* ppr 0 and 1: the plain check */
    assert_int_equal(gb_pulses_check_wheel(&t, &m, 1, GB_PULSES_REFUSE, 0.35, &rep), GB_EDATA);
    assert_non_null(strstr(gb_error_message(), "is neither a missing nor an extra pulse"));
    free(t);
}

/* after the check, the tape correction (gb_tape_estimate) is the geometry to apply:
 * it takes each line's average share of the revolution, the quantity the check
 * compares; with it the pulse-interval speed is the shaft's, without it each uneven
 * line shows as a speed of 1 / its width */
static void tape_correction_removes_the_wheel_geometry(void **state)
{
    (void)state;
    size_t n;
    double *t = true_edges(REVS, &n);
    for (int corr = 0; corr <= 1; corr++) {
        gb_tach_options o;
        gb_tach_options_init(&o, PPR);
        o.tape_correction = corr;
        gb_tach *tach = gb_tach_from_edges(t, n, &o);
        if (tach == NULL)
            fail_msg("tach: %s", gb_error_message());
        assert_int_equal(gb_tach_report(tach)->uneven, uneven_intervals(REVS));
        double *tm = NULL, *rpm = NULL;
        size_t m = 0;
        assert_int_equal(gb_tach_ias(tach, &tm, &rpm, &m), GB_OK);
        double worst = 0.0;
        for (size_t i = 0; i < m; i++) {
            /* the true speed at the interval's midpoint (linear run-up) */
            double truth = 60.0 * (F0 + BETA * tm[i]);
            double e = fabs(rpm[i] / truth - 1.0);
            worst = e > worst ? e : worst;
        }
        print_message("tape correction %d: pulse-interval speed within %.2e of the shaft's\n", corr, worst);
        if (corr) {
            /* stripes from the shares: the true geometry to the 1 % line jitter's
             * averaging (6 revolutions) and the run-up's bias */
            assert_true(worst < 5e-3);
            const double *st = gb_tach_stripe_angles(tach);
            assert_non_null(st);
        } else {
            assert_true(worst > 1.0);   /* the 0.46 line reads 2.2 times the speed */
        }
        free(tm);
        free(rpm);
        gb_tach_destroy(tach);
    }
    free(t);
}

int main(void)
{
    make_wheel();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(clean_wheel_passes),
        cmocka_unit_test(faults_are_repaired_next_to_true_edges),
        cmocka_unit_test(wrong_ppr_and_short_records_are_refused_clearly),
        cmocka_unit_test(tape_correction_removes_the_wheel_geometry),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
