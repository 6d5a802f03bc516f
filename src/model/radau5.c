/* Radau IIA, three stages, order 5 (Hairer & Wanner's RADAU5, "Solving ODEs II" IV.8 and
 * their radau5.f), for the first-order form y = [u, w] of a second-order system whose
 * Jacobian is [[0, I], [A, B]]: the stage systems' (gamma I - J) x = r solved through
 * the 8 x 8 Schur complement gamma^2 I - gamma B - A, a diagonal plus rank two (see
 * radau5.h). The tolerances are
 * used as given (like scipy's Radau, without RADAU5's rtol' = 0.1 rtol^(2/3)). */
#include "model/radau5.h"

#include "gearbench/error.h"

#include <math.h>
#include <string.h>

enum { N = GB_NDOF, NS = GB_NSTATE, NIT = 7 };

/* The step's loops over the 16 states run 4 wide in the AVX2 clones: the same bits (IEEE
 * operations in the same order, no contraction in ISO C), 15 % less time on the shipped
 * gearbox. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define GB_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define GB_CLONES
#endif

#define UROUND 1e-16
#define SAFE 0.9
#define FACL 5.0     /* the step shrinks at most 5x ... */
#define FACR 0.125   /* ... and grows at most 8x per step */
#define THET 0.001   /* Newton contraction above which the Jacobian is re-evaluated */
#define QUOT1 1.0    /* a proposed step within [1, 1.2] of the current one keeps it, and */
#define QUOT2 1.2    /* with it the factorisation */

/* The method's constants (radau5.f, RADCOR). */
static const double SQ6 = 2.4494897427831780982;
#define C1 ((4.0 - SQ6) / 10.0)
#define C2 ((4.0 + SQ6) / 10.0)
#define C1M1 (C1 - 1.0)
#define C2M1 (C2 - 1.0)
#define C1MC2 (C1 - C2)
#define DD1 (-(13.0 + 7.0 * SQ6) / 3.0)
#define DD2 ((-13.0 + 7.0 * SQ6) / 3.0)
#define DD3 (-1.0 / 3.0)
static const double T11 = 9.1232394870892942792e-02, T12 = -0.14125529502095420843,
                    T13 = -3.0029194105147424492e-02, T21 = 0.24171793270710701896,
                    T22 = 0.20412935229379993199, T23 = 0.38294211275726193779,
                    T31 = 0.96604818261509293619;
static const double TI11 = 4.3255798900631553510, TI12 = 0.33919925181580986954,
                    TI13 = 0.54177053993587487119, TI21 = -4.1787185915519047273,
                    TI22 = -0.32768282076106238708, TI23 = 0.47662355450055045196,
                    TI31 = -0.50287263494578687595, TI32 = 2.5719269498556054292,
                    TI33 = -0.59603920482822492497;
/* 1 / gamma0 (the real eigenvalue of A^-1) and alpha + i beta (the complex pair). */
#define CBRT81 4.3267487109222250   /* 81^(1/3) */
#define CBRT9 2.0800838230519041    /* 9^(1/3) */
#define U1 (30.0 / (6.0 + CBRT81 - CBRT9))
#define ALPH0 ((12.0 - CBRT81 + CBRT9) / 60.0)
#define BETA0 ((CBRT81 + CBRT9) * 1.7320508075688772935 / 60.0)
#define ALPH (ALPH0 / (ALPH0 * ALPH0 + BETA0 * BETA0))
#define BETA (BETA0 / (ALPH0 * ALPH0 + BETA0 * BETA0))

/* ---- the two stage systems through the Schur complement ----------------------------- */

/* With A = diag(a) + U P^T and B = diag(b) + U Q^T (radau5.h), the Schur complement
 * S = g^2 I - g B - A is diag(d) - U W^T with d = g^2 - g b - a and W = g Q + P: a
 * diagonal plus rank two, solved by Woodbury's identity, S^-1 s = x0 + Y C^-1 W^T x0
 * with x0 = D^-1 s, Y = D^-1 U and the 2 x 2 capacitance C = I - W^T Y. The real
 * system (g = gamma1) and the complex one (g = alpha + i beta, in real arithmetic). */

GB_CLONES static int factor(gb_radau5 *r, double h)
{
    const gb_model_jac_factors *J = &r->J;
    double g = U1 / h, gr = ALPH / h, gi = BETA / h;
    double sr = gr * gr - gi * gi, si = 2.0 * gr * gi;
    double c1[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
    double c2r[2][2] = {{1.0, 0.0}, {0.0, 1.0}}, c2i[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
    r->nlu++;
    for (int i = 0; i < N; i++) {
        double d1 = g * g - g * J->b[i] - J->a[i];
        double d2r = sr - gr * J->b[i] - J->a[i], d2i = si - gi * J->b[i];
        double den = d2r * d2r + d2i * d2i;
        if (!(fabs(d1) > 0.0) || !(den > 0.0) || !isfinite(d1) || !isfinite(den))
            return -1;
        double e1 = 1.0 / d1, e2r = d2r / den, e2i = -d2i / den;
        r->dinv1[i] = e1;
        r->dinv2r[i] = e2r;
        r->dinv2i[i] = e2i;
        for (int c = 0; c < 2; c++) {
            double u = J->U[i][c];
            r->w1[i][c] = g * J->Q[i][c] + J->P[i][c];
            r->w2r[i][c] = gr * J->Q[i][c] + J->P[i][c];
            r->w2i[i][c] = gi * J->Q[i][c];
            r->y1[i][c] = e1 * u;
            r->y2r[i][c] = e2r * u;
            r->y2i[i][c] = e2i * u;
        }
        for (int a = 0; a < 2; a++)
            for (int c = 0; c < 2; c++) {
                c1[a][c] -= r->w1[i][a] * r->y1[i][c];
                c2r[a][c] -= r->w2r[i][a] * r->y2r[i][c] - r->w2i[i][a] * r->y2i[i][c];
                c2i[a][c] -= r->w2r[i][a] * r->y2i[i][c] + r->w2i[i][a] * r->y2r[i][c];
            }
    }
    /* the capacitances' inverses; det S = det D det C */
    double det1 = c1[0][0] * c1[1][1] - c1[0][1] * c1[1][0];
    double detr = c2r[0][0] * c2r[1][1] - c2i[0][0] * c2i[1][1] -
                  (c2r[0][1] * c2r[1][0] - c2i[0][1] * c2i[1][0]);
    double deti = c2r[0][0] * c2i[1][1] + c2i[0][0] * c2r[1][1] -
                  (c2r[0][1] * c2i[1][0] + c2i[0][1] * c2r[1][0]);
    double dd = detr * detr + deti * deti;
    if (!(fabs(det1) > 0.0) || !(dd > 0.0) || !isfinite(det1) || !isfinite(dd))
        return -1;
    double i1 = 1.0 / det1, ir = detr / dd, ii = -deti / dd;
    r->ci1[0][0] = c1[1][1] * i1;
    r->ci1[0][1] = -c1[0][1] * i1;
    r->ci1[1][0] = -c1[1][0] * i1;
    r->ci1[1][1] = c1[0][0] * i1;
    /* C^-1 = adj(C) / det C, adj = [[c11, -c01], [-c10, c00]] */
    double ar[2][2] = {{c2r[1][1], -c2r[0][1]}, {-c2r[1][0], c2r[0][0]}};
    double ai[2][2] = {{c2i[1][1], -c2i[0][1]}, {-c2i[1][0], c2i[0][0]}};
    for (int a = 0; a < 2; a++)
        for (int c = 0; c < 2; c++) {
            r->ci2r[a][c] = ar[a][c] * ir - ai[a][c] * ii;
            r->ci2i[a][c] = ar[a][c] * ii + ai[a][c] * ir;
        }
    r->g1 = g;
    r->g2r = gr;
    r->g2i = gi;
    r->h_lu = h;
    r->have_lu = 1;
    return 0;
}

/* (g1 I - J) x = b in place (b[16]). */
GB_CLONES static void solve1(const gb_radau5 *r, double *b)
{
    const gb_model_jac_factors *J = &r->J;
    double g = r->g1, x[N], qb0 = 0.0, qb1 = 0.0;
    for (int j = 0; j < N; j++) {
        qb0 += J->Q[j][0] * b[j];
        qb1 += J->Q[j][1] * b[j];
    }
    /* s = r_w + (g I - B) r_u, then x0 = D^-1 s and its projection W^T x0 */
    double p0 = 0.0, p1 = 0.0;
    for (int i = 0; i < N; i++) {
        double s = b[N + i] + (g - J->b[i]) * b[i] - J->U[i][0] * qb0 - J->U[i][1] * qb1;
        x[i] = r->dinv1[i] * s;
        p0 += r->w1[i][0] * x[i];
        p1 += r->w1[i][1] * x[i];
    }
    double e0 = r->ci1[0][0] * p0 + r->ci1[0][1] * p1;
    double e1 = r->ci1[1][0] * p0 + r->ci1[1][1] * p1;
    for (int i = 0; i < N; i++) {
        double xu = x[i] + r->y1[i][0] * e0 + r->y1[i][1] * e1;
        b[N + i] = g * xu - b[i];
        b[i] = xu;
    }
}

/* ((g2r + i g2i) I - J) (br + i bi) = the same, in place. */
GB_CLONES static void solve2(const gb_radau5 *r, double *br, double *bi)
{
    const gb_model_jac_factors *J = &r->J;
    double gr = r->g2r, gi = r->g2i, xr[N], xi[N];
    double qr0 = 0.0, qr1 = 0.0, qi0 = 0.0, qi1 = 0.0;
    for (int j = 0; j < N; j++) {
        qr0 += J->Q[j][0] * br[j];
        qr1 += J->Q[j][1] * br[j];
        qi0 += J->Q[j][0] * bi[j];
        qi1 += J->Q[j][1] * bi[j];
    }
    double pr0 = 0.0, pr1 = 0.0, pi0 = 0.0, pi1 = 0.0;
    for (int i = 0; i < N; i++) {
        double sr = br[N + i] + (gr - J->b[i]) * br[i] - gi * bi[i] - J->U[i][0] * qr0 -
                    J->U[i][1] * qr1;
        double si = bi[N + i] + (gr - J->b[i]) * bi[i] + gi * br[i] - J->U[i][0] * qi0 -
                    J->U[i][1] * qi1;
        double dr = r->dinv2r[i], di = r->dinv2i[i];
        xr[i] = dr * sr - di * si;
        xi[i] = dr * si + di * sr;
        pr0 += r->w2r[i][0] * xr[i] - r->w2i[i][0] * xi[i];
        pi0 += r->w2r[i][0] * xi[i] + r->w2i[i][0] * xr[i];
        pr1 += r->w2r[i][1] * xr[i] - r->w2i[i][1] * xi[i];
        pi1 += r->w2r[i][1] * xi[i] + r->w2i[i][1] * xr[i];
    }
    double er0 = r->ci2r[0][0] * pr0 - r->ci2i[0][0] * pi0 + r->ci2r[0][1] * pr1 -
                 r->ci2i[0][1] * pi1;
    double ei0 = r->ci2r[0][0] * pi0 + r->ci2i[0][0] * pr0 + r->ci2r[0][1] * pi1 +
                 r->ci2i[0][1] * pr1;
    double er1 = r->ci2r[1][0] * pr0 - r->ci2i[1][0] * pi0 + r->ci2r[1][1] * pr1 -
                 r->ci2i[1][1] * pi1;
    double ei1 = r->ci2r[1][0] * pi0 + r->ci2i[1][0] * pr0 + r->ci2r[1][1] * pi1 +
                 r->ci2i[1][1] * pr1;
    for (int i = 0; i < N; i++) {
        double ur = xr[i] + r->y2r[i][0] * er0 - r->y2i[i][0] * ei0 + r->y2r[i][1] * er1 -
                    r->y2i[i][1] * ei1;
        double ui = xi[i] + r->y2r[i][0] * ei0 + r->y2i[i][0] * er0 + r->y2r[i][1] * ei1 +
                    r->y2i[i][1] * er1;
        br[N + i] = gr * ur - gi * ui - br[i];
        bi[N + i] = gr * ui + gi * ur - bi[i];
        br[i] = ur;
        bi[i] = ui;
    }
}

/* ---- the integrator ------------------------------------------------------------------ */

void gb_radau5_init(gb_radau5 *r, gb_radau5_rhs f, gb_radau5_jac jac, void *user, double rtol,
                    const double atol[GB_NSTATE])
{
    memset(r, 0, sizeof *r);
    r->f = f;
    r->jac = jac;
    r->user = user;
    r->rtol = rtol;
    memcpy(r->atol, atol, sizeof r->atol);
}

int gb_radau5_reset(gb_radau5 *r, double t0, const double y0[GB_NSTATE], double h0)
{
    r->t = r->told = t0;
    memcpy(r->y, y0, sizeof r->y);
    memset(r->cont, 0, sizeof r->cont);
    memcpy(r->cont[0], y0, sizeof r->y);
    r->h = h0;
    r->hold = h0;
    r->first = 1;
    r->reject = 0;
    r->have_jac = r->jac_fresh = r->have_lu = r->started = 0;
    r->theta = r->faccon = 1.0;
    r->hacc = r->erracc = 0.0;
    r->steps = r->rejected = r->nfe = r->njac = r->nlu = 0;
    if (r->f(t0, r->y, r->f0, r->user) != 0)
        return gb_error_set(GB_ESOLVER, "radau5: the right-hand side fails at the start");
    r->nfe = 1;
    return GB_OK;
}

GB_CLONES static void radau5_dense(const gb_radau5 *r, double t, double y[GB_NSTATE])
{
    double hs = r->t - r->told;
    double s = hs > 0.0 ? (t - r->t) / hs : 0.0;
    for (int i = 0; i < NS; i++)
        y[i] = r->cont[0][i] +
               s * (r->cont[1][i] + (s - C2M1) * (r->cont[2][i] + (s - C1M1) * r->cont[3][i]));
}

static double wnorm(const double *x, const double *scal)
{
    double s = 0.0;
    for (int i = 0; i < NS; i++) {
        double q = x[i] * scal[i];
        s += q * q;
    }
    return sqrt(s / NS);
}

/* The step's sections, inlined into each clone of radau5_step (the default target's
 * code is a subset of every clone's). */
#define STEP_PART static inline __attribute__((always_inline))

/* starting values of the stage increments z (and w = T^-1 z): zero, or the last
 * collocation polynomial extrapolated to the new step h */
STEP_PART void start_values(const gb_radau5 *r, double h, double z[3][NS], double w[3][NS])
{
    if (r->first || !r->started) {
        memset(z, 0, 3 * sizeof z[0]);
        memset(w, 0, 3 * sizeof w[0]);
        return;
    }
    double c3q = h / r->hold, c1q = C1 * c3q, c2q = C2 * c3q;
    for (int i = 0; i < NS; i++) {
        double ak1 = r->cont[1][i], ak2 = r->cont[2][i], ak3 = r->cont[3][i];
        double a = c1q * (ak1 + (c1q - C2M1) * (ak2 + (c1q - C1M1) * ak3));
        double b = c2q * (ak1 + (c2q - C2M1) * (ak2 + (c2q - C1M1) * ak3));
        double c = c3q * (ak1 + (c3q - C2M1) * (ak2 + (c3q - C1M1) * ak3));
        z[0][i] = a;
        z[1][i] = b;
        z[2][i] = c;
        w[0][i] = TI11 * a + TI12 * b + TI13 * c;
        w[1][i] = TI21 * a + TI22 * b + TI23 * c;
        w[2][i] = TI31 * a + TI32 * b + TI33 * c;
    }
}

enum { NEWTON_OK, NEWTON_SLOW, NEWTON_FAILED };

/* The simplified Newton iteration on the collocation system: NEWTON_OK (converged,
 * *newt iterations), NEWTON_SLOW (converging too slowly to finish in NIT: r->h and
 * r->reject set for a smaller step with the same Jacobian), NEWTON_FAILED (divergence,
 * a failing f or NaN). */
STEP_PART int newton(gb_radau5 *r, double h, const double *scal, double fnewt, double z[3][NS],
                     double w[3][NS], int *newt_out)
{
    const double fac1 = U1 / h, alphn = ALPH / h, betan = BETA / h;
    int newt = 0;
    double dynold = 0.0, thqold = 0.0;
    r->faccon = pow(fmax(r->faccon, UROUND), 0.8);
    r->theta = THET;
    for (;;) {
        if (newt >= NIT)
            return NEWTON_FAILED;
        double ys[NS], a1[NS], a2[NS], a3[NS];
        int bad = 0;
        for (int i = 0; i < NS; i++)
            ys[i] = r->y[i] + z[0][i];
        bad |= r->f(r->t + C1 * h, ys, a1, r->user);
        for (int i = 0; i < NS; i++)
            ys[i] = r->y[i] + z[1][i];
        bad |= r->f(r->t + C2 * h, ys, a2, r->user);
        for (int i = 0; i < NS; i++)
            ys[i] = r->y[i] + z[2][i];
        bad |= r->f(r->t + h, ys, a3, r->user);
        r->nfe += 3;
        if (bad)
            return NEWTON_FAILED;
        double im[NS];
        for (int i = 0; i < NS; i++) {
            double p = TI11 * a1[i] + TI12 * a2[i] + TI13 * a3[i];
            double q = TI21 * a1[i] + TI22 * a2[i] + TI23 * a3[i];
            double s = TI31 * a1[i] + TI32 * a2[i] + TI33 * a3[i];
            z[0][i] = p - fac1 * w[0][i];
            z[1][i] = q - alphn * w[1][i] + betan * w[2][i];
            im[i] = s - alphn * w[2][i] - betan * w[1][i];
        }
        solve1(r, z[0]);
        solve2(r, z[1], im);
        memcpy(z[2], im, sizeof im);
        newt++;
        *newt_out = newt;
        double d = 0.0;
        for (int i = 0; i < NS; i++) {
            double q1 = z[0][i] * scal[i], q2 = z[1][i] * scal[i], q3 = z[2][i] * scal[i];
            d += q1 * q1 + q2 * q2 + q3 * q3;
        }
        double dyno = sqrt(d / (3 * NS));
        if (!isfinite(dyno))
            return NEWTON_FAILED;
        if (newt > 1 && newt < NIT) {
            double thq = dyno / dynold;
            r->theta = newt == 2 ? thq : sqrt(thq * thqold);
            thqold = thq;
            if (r->theta < 0.99) {
                r->faccon = r->theta / (1.0 - r->theta);
                double dyth = r->faccon * dyno / fnewt;
                for (int k = newt; k < NIT - 1; k++)
                    dyth *= r->theta;   /* theta^(NIT - 1 - newt) */
                if (dyth >= 1.0) {
                    /* too slow to converge in time: a smaller step, same Jacobian */
                    double qnewt = fmax(1e-4, fmin(20.0, dyth));
                    r->h = 0.8 * pow(qnewt, -1.0 / (4.0 + NIT - 1 - newt)) * h;
                    r->reject = 1;
                    return NEWTON_SLOW;
                }
            } else {
                return NEWTON_FAILED;
            }
        }
        dynold = fmax(dyno, UROUND);
        for (int i = 0; i < NS; i++) {
            w[0][i] += z[0][i];
            w[1][i] += z[1][i];
            w[2][i] += z[2][i];
            z[0][i] = T11 * w[0][i] + T12 * w[1][i] + T13 * w[2][i];
            z[1][i] = T21 * w[0][i] + T22 * w[1][i] + T23 * w[2][i];
            z[2][i] = T31 * w[0][i] + w[1][i];
        }
        if (r->faccon * dyno <= fnewt)
            return NEWTON_OK;
    }
}

/* The embedded error estimate (Hairer & Wanner's, with the extra f evaluation on the
 * first or a rejected step): *err >= 1e-10; non-zero when that f fails. */
STEP_PART int error_estimate(gb_radau5 *r, double h, const double *scal, double z[3][NS], double *err)
{
    double e[NS], f2[NS];
    double hee1 = DD1 / h, hee2 = DD2 / h, hee3 = DD3 / h;
    for (int i = 0; i < NS; i++) {
        f2[i] = hee1 * z[0][i] + hee2 * z[1][i] + hee3 * z[2][i];
        e[i] = f2[i] + r->f0[i];
    }
    solve1(r, e);
    *err = fmax(wnorm(e, scal), 1e-10);
    if (*err >= 1.0 && (r->first || r->reject)) {
        double ys[NS], fy[NS];
        for (int i = 0; i < NS; i++)
            ys[i] = r->y[i] + e[i];
        if (r->f(r->t, ys, fy, r->user) != 0)
            return 1;
        r->nfe++;
        for (int i = 0; i < NS; i++)
            e[i] = fy[i] + f2[i];
        solve1(r, e);
        *err = fmax(wnorm(e, scal), 1e-10);
    }
    return 0;
}

/* An accepted step of h: the new state, the dense output, f there, and the next step
 * (h / quot from the error, Gustafsson's controller, kept at h with its factorisation
 * when close). */
STEP_PART int accept_step(gb_radau5 *r, double h, double quot, double err, int landing, double t_limit,
                          double z[3][NS])
{
    double hnew = h / quot;
    if (!r->first) {
        /* Gustafsson's predictive controller */
        double facgus = (r->hacc / h) * sqrt(sqrt(err * err / r->erracc)) / SAFE;
        facgus = fmax(FACR, fmin(FACL, facgus));
        quot = fmax(quot, facgus);
        hnew = h / quot;
    }
    r->hacc = h;
    r->erracc = fmax(1e-2, err);
    r->first = 0;
    r->told = r->t;
    r->hold = h;
    r->t = landing ? t_limit : r->t + h;
    for (int i = 0; i < NS; i++) {
        r->y[i] += z[2][i];
        double c1 = (z[1][i] - z[2][i]) * (1.0 / C2M1);
        double ak = (z[0][i] - z[1][i]) * (1.0 / C1MC2);
        double ac3 = (ak - z[0][i] * (1.0 / C1)) * (1.0 / C2);
        double c2 = (ak - c1) * (1.0 / C1M1);
        r->cont[0][i] = r->y[i];
        r->cont[1][i] = c1;
        r->cont[2][i] = c2;
        r->cont[3][i] = c2 - ac3;
    }
    memcpy(r->z, z, 3 * sizeof z[0]);
    r->started = 1;
    if (r->f(r->t, r->y, r->f0, r->user) != 0)
        return gb_error_set(GB_ESOLVER, "radau5: the right-hand side fails at t = %.17g s", r->t);
    r->nfe++;
    r->steps++;
    if (r->reject)
        hnew = fmin(hnew, h);
    r->reject = 0;
    double qt = hnew / h;
    /* (a step cut short to land on t_limit proposes its successor as any other: past a
     * cell edge the solution is less smooth, and measured, keeping the longer uncut step
     * there costs more rejections than it saves) */
    if (!landing && r->theta <= THET && qt >= QUOT1 && qt <= QUOT2)
        hnew = h;   /* keep the step and its factorisation */
    r->h = hnew;
    r->jac_fresh = 0;
    if (r->theta > THET)
        r->have_jac = 0;
    return GB_OK;
}

/* A rejected attempt: the step to try next, and a fresh Jacobian unless this one is. */
STEP_PART void reject_step(gb_radau5 *r, double hnext)
{
    r->h = hnext;
    r->reject = 1;
    r->rejected++;
    if (!r->jac_fresh)
        r->have_jac = 0;
}

GB_CLONES static int radau5_step(gb_radau5 *r, double t_limit)
{
    double scal[NS];   /* 1 / (atol + rtol |y|) */
    for (int i = 0; i < NS; i++)
        scal[i] = 1.0 / (r->atol[i] + r->rtol * fabs(r->y[i]));
    double fnewt = fmax(10.0 * UROUND / r->rtol, fmin(0.03, sqrt(r->rtol)));
    int nfail = 0;
    for (;;) {
        if (++nfail > 60)
            return gb_error_set(GB_ESOLVER, "radau5: too many failed attempts at t = %.17g s",
                                r->t);
        double h = r->h, rem = t_limit - r->t;
        int landing = 0;
        if (h >= rem * (1.0 - 1e-12)) {
            h = rem;
            landing = 1;
        }
        if (!(h > 1e-14 * fmax(fabs(r->t), 1e-3)) || !isfinite(h))
            return gb_error_set(GB_ESOLVER, "radau5: step size %g s too small at t = %.17g s",
                                h, r->t);
        if (!r->have_jac) {
            if (r->jac(r->t, r->y, &r->J, r->user) != 0)
                return gb_error_set(GB_ESOLVER, "radau5: the Jacobian fails at t = %.17g s",
                                    r->t);
            r->njac++;
            r->have_jac = r->jac_fresh = 1;
            r->have_lu = 0;
        }
        if (!r->have_lu || h != r->h_lu) {
            if (factor(r, h) != 0) {
                r->h = 0.5 * h;
                r->have_lu = 0;
                continue;
            }
        }
        double z[3][NS], w[3][NS];
        start_values(r, h, z, w);
        int newt = 0;
        const int nw = newton(r, h, scal, fnewt, z, w, &newt);
        if (nw == NEWTON_FAILED) {
            /* divergence or a failing f: halve the step, with a fresh Jacobian */
            reject_step(r, 0.5 * h);
            continue;
        }
        if (nw == NEWTON_SLOW) {
            r->rejected++;
            continue;
        }
        double err;
        if (error_estimate(r, h, scal, z, &err) != 0) {
            r->h = 0.5 * h;
            r->reject = 1;
            r->rejected++;
            continue;
        }
        /* new step size */
        double fac = fmin(SAFE, SAFE * (1 + 2 * NIT) / (newt + 2 * NIT));
        double quot = fmax(FACR, fmin(FACL, sqrt(sqrt(err)) / fac));   /* err^(1/4) */
        if (err < 1.0)
            return accept_step(r, h, quot, err, landing, t_limit, z);
        reject_step(r, r->first ? 0.1 * h : h / quot);
    }
}

/* The clones are static and called through these two so that their dispatchers stay
 * inside libgearbench.so: GCC exports the resolver of a non-static target_clones function
 * whatever -fvisibility=hidden says (docs/library.md, "Visibility"). */
void gb_radau5_dense(const gb_radau5 *r, double t, double y[GB_NSTATE])
{
    radau5_dense(r, t, y);
}

void gb_radau5_dense_poly(const double cont[4][GB_NSTATE], double told, double tnew, double t,
                          double y[GB_NSTATE])
{
    /* radau5_dense's arithmetic, operation for operation */
    double hs = tnew - told;
    double s = hs > 0.0 ? (t - tnew) / hs : 0.0;
    for (int i = 0; i < NS; i++)
        y[i] = cont[0][i] + s * (cont[1][i] + (s - C2M1) * (cont[2][i] + (s - C1M1) * cont[3][i]));
}

int gb_radau5_step(gb_radau5 *r, double t_limit)
{
    return radau5_step(r, t_limit);
}
