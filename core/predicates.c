/* predicates.c: exact orient3d / insphere / coplanar in-circle signs with a
 * per-call floating-point filter and an exact expansion-arithmetic fallback.
 * Thread-safe: no globals, no exactinit; all scratch space is on the stack
 * (at most ~120 KB, in the exact insphere with inexact differences).
 * Exactness needs IEEE binary64 round-to-nearest-even without extended
 * precision or FMA contraction of the expansion code, and inputs with
 * |x| <= DL_COORD_MAX and x == 0 or |x| >= DL_COORD_MIN (see the bound
 * notes below and predicates.h). */
#include "predicates.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "predicates_internal.h"

#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0 || DBL_MANT_DIG != 53
#error "predicates.c needs binary64 arithmetic without extended precision"
#endif

/* ---- Filter error bounds ------------------------------------------------
 * Model: fl(x op y) = (x op y)(1 + d), |d| <= EPS = 2^-53 (no underflow:
 * in the coordinate range of predicates.h every coordinate is a multiple
 * of 2^-152, the ulp of DL_COORD_MIN, so every nonzero value of degree
 * k <= 5 computed here has magnitude >= 2^(-152k) >= 2^-760 and stays
 * normal; the same granularity makes the exact products below exact). Distributing the (1 + d) factors, the computed
 * determinant is sum_i T_i * prod_i, where T_i are the exact monomials (in
 * the exact coordinate differences) of the expression tree and prod_i is a
 * product of at most n factors (1 + d); hence |det - exact| <= gamma_n * P,
 * gamma_n = n EPS / (1 - n EPS), P = sum |T_i|. The same tree with every
 * -/+ turned into + and the leaves made absolute computes Pc >= P (1-EPS)^m
 * (m = n here), and the bound itself is rounded once more, so a sound
 * constant is C >= gamma_n / (1 - EPS)^(m+1) ~ n EPS (1 + (2n+1) EPS);
 * n EPS (1 + 2^-40) exceeds that for every n used here and is exact.
 * n counts roundings on the longest path of a monomial, e.g. orient3d:
 * 3 differences, 1 product and 1 subtraction in the 2x2 minor, 1 product
 * and 2 sums at the top: n = 8. Shewchuk's finer analysis gives 7 (orient3d)
 * and 16 (insphere); ours is slightly looser and self-derived. */
#define EPS 0x1p-53
#define ERRBOUND(n) ((n) * EPS * (1.0 + 0x1p-40))
#define O2_BOUND ERRBOUND(4)  /* diff, diff, product, subtraction */
#define O3_BOUND ERRBOUND(8)  /* minor 4, product, sub, product, sum */
#define IC_BOUND ERRBOUND(12) /* minor 4 + lift 5 + product + 2 sums */
#define IS_BOUND ERRBOUND(16) /* 3x3 8 + lift 5 + product + sub + sum */

/* ---- Expansion arithmetic -----------------------------------------------
 * An expansion is an array of doubles, nonoverlapping, sorted by increasing
 * magnitude, without zeros (length 0 is the value 0); its value is the
 * exact sum and its sign is the sign of the last component. The algorithms
 * are Knuth's TwoSum, Dekker's (or an FMA) TwoProduct and the merge-sum and
 * scale of Shewchuk (1997), written anew. Output sizes are worst cases: a
 * sum has at most elen + flen components, a scale at most 2 * elen. */

/* a + b = *s + *t exactly, *s = fl(a + b). */
static inline void two_sum(double a, double b, double *s, double *t)
{
    double x = a + b;
    double bv = x - a;
    double av = x - bv;
    *t = (a - av) + (b - bv);
    *s = x;
}

#ifndef FP_FAST_FMA
/* a = *hi + *lo with both halves of at most 26 significant bits, so that
 * products of halves are exact (Dekker). |a| <= 1e300 here: no overflow. */
static inline void split(double a, double *hi, double *lo)
{
    double c = 134217729.0 * a; /* 2^27 + 1 */
    double big = c - a;
    *hi = c - big;
    *lo = a - *hi;
}
#endif

/* a * b = *p + *e exactly, *p = fl(a * b). */
static inline void two_prod(double a, double b, double *p, double *e)
{
    double x = a * b;
#ifdef FP_FAST_FMA
    *e = fma(a, b, -x);
#else
    double ah, al, bh, bl;
    split(a, &ah, &al);
    split(b, &bh, &bl);
    *e = al * bl - (((x - ah * bh) - al * bh) - ah * bl);
#endif
    *p = x;
}

/* h = e + f. h must not alias e or f. The merge by magnitude followed by a
 * chain of TwoSums keeps the result nonoverlapping (Shewchuk, Theorem 13;
 * starting from q = 0 the first step is the FastTwoSum of the paper). */
static int exp_sum(int elen, const double *e, int flen, const double *f,
                   double *h)
{
    int i = 0, j = 0, k = 0;
    double q = 0.0, hh;
    while (i < elen || j < flen) {
        double g;
        if (j >= flen || (i < elen && fabs(e[i]) <= fabs(f[j])))
            g = e[i++];
        else
            g = f[j++];
        two_sum(q, g, &q, &hh);
        if (hh != 0.0)
            h[k++] = hh;
    }
    if (q != 0.0)
        h[k++] = q;
    return k;
}

/* h = e * b (Shewchuk, Theorem 19). h must not alias e. */
static int exp_scale(int elen, const double *e, double b, double *h)
{
    int k = 0;
    double q, hh, p1, p0, s;
    if (elen == 0 || b == 0.0)
        return 0;
    two_prod(e[0], b, &q, &hh);
    if (hh != 0.0)
        h[k++] = hh;
    for (int i = 1; i < elen; i++) {
        two_prod(e[i], b, &p1, &p0);
        two_sum(q, p0, &s, &hh);
        if (hh != 0.0)
            h[k++] = hh;
        two_sum(p1, s, &q, &hh);
        if (hh != 0.0)
            h[k++] = hh;
    }
    if (q != 0.0)
        h[k++] = q;
    return k;
}

static void exp_neg(int elen, double *e)
{
    for (int i = 0; i < elen; i++)
        e[i] = -e[i];
}

static int exp_sign(int elen, const double *e)
{
    if (elen == 0)
        return 0;
    return e[elen - 1] > 0.0 ? 1 : -1;
}

/* ---- Exact building blocks ----------------------------------------------
 * Sizes (components, worst case): */
#define L_M2 4                 /* p_i q_j - q_i p_j of single doubles */
#define L_O2 (3 * L_M2)        /* orient2d of raw coordinates */
#define L_D3 (3 * 2 * L_M2)    /* 3x3 determinant from three minors */
#define L_O3 (4 * L_D3)        /* orient3d of raw coordinates */
#define L_W 6                  /* x^2 + y^2 + z^2 */
#define L_LM(t) (2 * L_W * (t)) /* lift * t-component expansion */

/* h = p_i q_j - q_i p_j. */
static int minor2(const double *p, const double *q, int i, int j, double *h)
{
    double x[2], y[2];
    int xl = 0, yl = 0;
    two_prod(p[i], q[j], &x[1], &x[0]);
    two_prod(-q[i], p[j], &y[1], &y[0]);
    double xs[2], ys[2];
    for (int k = 0; k < 2; k++) {
        if (x[k] != 0.0)
            xs[xl++] = x[k];
        if (y[k] != 0.0)
            ys[yl++] = y[k];
    }
    return exp_sum(xl, xs, yl, ys, h);
}

/* h = z1 * m23 - z2 * m13 + z3 * m12: a 3x3 determinant expanded along its
 * third column, the m's being the xy minors of the other two rows. */
static int det3_minors(double z1, int l23, const double *m23, double z2,
                       int l13, const double *m13, double z3, int l12,
                       const double *m12, double *h)
{
    double t1[2 * L_M2], t2[2 * L_M2], t3[2 * L_M2], s[4 * L_M2];
    int n1 = exp_scale(l23, m23, z1, t1);
    int n2 = exp_scale(l13, m13, -z2, t2);
    int n3 = exp_scale(l12, m12, z3, t3);
    int ns = exp_sum(n1, t1, n2, t2, s);
    return exp_sum(ns, s, n3, t3, h);
}

/* The four 3x3 determinants [bcd], [acd], [abd], [abc] of the rows p[0..3]
 * (single doubles each): d[k] gets the one without row k. */
static void four_det3(const double *const p[4], double d[4][L_D3], int n[4])
{
    double m[6][L_M2];
    int ml[6];
    /* pairs: 0:01 1:02 2:03 3:12 4:13 5:23 */
    static const int pr[6][2] = {{0,1},{0,2},{0,3},{1,2},{1,3},{2,3}};
    for (int k = 0; k < 6; k++)
        ml[k] = minor2(p[pr[k][0]], p[pr[k][1]], 0, 1, m[k]);
    n[0] = det3_minors(p[1][2], ml[5], m[5], p[2][2], ml[4], m[4],
                       p[3][2], ml[3], m[3], d[0]);
    n[1] = det3_minors(p[0][2], ml[5], m[5], p[2][2], ml[2], m[2],
                       p[3][2], ml[1], m[1], d[1]);
    n[2] = det3_minors(p[0][2], ml[4], m[4], p[1][2], ml[2], m[2],
                       p[3][2], ml[0], m[0], d[2]);
    n[3] = det3_minors(p[0][2], ml[3], m[3], p[1][2], ml[1], m[1],
                       p[2][2], ml[0], m[0], d[3]);
}

/* w = v0^2 + v1^2 + v2^2. */
static int lift_exp(const double *v, double *w)
{
    double s[3][2], t[4];
    int sl[3];
    for (int k = 0; k < 3; k++) {
        double hi, lo;
        two_prod(v[k], v[k], &hi, &lo);
        sl[k] = 0;
        if (lo != 0.0)
            s[k][sl[k]++] = lo;
        if (hi != 0.0)
            s[k][sl[k]++] = hi;
    }
    int tl = exp_sum(sl[0], s[0], sl[1], s[1], t);
    return exp_sum(tl, t, sl[2], s[2], w);
}

/* h = w * t, tlen <= L_O3; h holds L_LM(tlen) doubles. */
static int lift_mul(int wlen, const double *w, int tlen, const double *t,
                    double *h)
{
    double sc[2 * L_O3], tmp[L_LM(L_O3)];
    double *acc = h, *nxt = tmp;
    int alen = 0;
    for (int i = 0; i < wlen; i++) {
        int sl = exp_scale(tlen, t, w[i], sc);
        alen = exp_sum(alen, acc, sl, sc, nxt);
        double *sw = acc;
        acc = nxt;
        nxt = sw;
    }
    if (acc != h)
        memcpy(h, acc, (size_t)alen * sizeof *h);
    return alen;
}

/* d[k] = p[k] - o for the n points; returns 1 when all differences are
 * exact doubles (common for clustered points, Sterbenz), enabling the
 * cheaper difference-based exact evaluations. */
static int exact_diffs(const double *const *p, int n, const double *o,
                       double d[][3])
{
    int exact = 1;
    for (int k = 0; k < n; k++)
        for (int i = 0; i < 3; i++) {
            double s, t;
            two_sum(p[k][i], -o[i], &s, &t);
            d[k][i] = s;
            exact &= t == 0.0;
        }
    return exact;
}

/* ---- orient3d */

/* det[b-a; c-a; d-a] in floating point, expanded along the z column like
 * the exact versions; *bound is the error bound of the header comment. */
static inline double orient3d_filter(const double *a, const double *b,
                                     const double *c, const double *d,
                                     double *bound)
{
    double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
    double vxwy = vx * wy, wxvy = wx * vy;
    double uxwy = ux * wy, wxuy = wx * uy;
    double uxvy = ux * vy, vxuy = vx * uy;
    double det = (uz * (vxwy - wxvy) - vz * (uxwy - wxuy))
               + wz * (uxvy - vxuy);
    double perm = (fabs(uz) * (fabs(vxwy) + fabs(wxvy))
                   + fabs(vz) * (fabs(uxwy) + fabs(wxuy)))
                + fabs(wz) * (fabs(uxvy) + fabs(vxuy));
    *bound = O3_BOUND * perm;
    return det;
}

/* Raw-coordinate orient3d: det[b-a; c-a; d-a] = -det4[p 1] =
 * [bcd] - [acd] + [abd] - [abc] (3x3 determinants of the raw points). */
static int orient3d_raw_exp(const double *a, const double *b,
                            const double *c, const double *d, double *h)
{
    const double *const p[4] = {a, b, c, d};
    double t[4][L_D3], s1[2 * L_D3], s2[2 * L_D3];
    int n[4];
    four_det3(p, t, n);
    exp_neg(n[1], t[1]);
    exp_neg(n[3], t[3]);
    int l1 = exp_sum(n[0], t[0], n[1], t[1], s1);
    int l2 = exp_sum(n[2], t[2], n[3], t[3], s2);
    return exp_sum(l1, s1, l2, s2, h);
}

int dl_pred_orient3d_raw(const double *a, const double *b, const double *c,
                         const double *d)
{
    double h[L_O3];
    return exp_sign(orient3d_raw_exp(a, b, c, d, h), h);
}

int dl_pred_orient3d_exact(const double *a, const double *b,
                           const double *c, const double *d)
{
    const double *const p[3] = {b, c, d};
    double u[3][3];
    if (!exact_diffs(p, 3, a, u))
        return dl_pred_orient3d_raw(a, b, c, d);
    /* det[u0; u1; u2] along the z column, minors of single doubles */
    double m01[L_M2], m02[L_M2], m12[L_M2], h[L_D3];
    int l01 = minor2(u[0], u[1], 0, 1, m01);
    int l02 = minor2(u[0], u[2], 0, 1, m02);
    int l12 = minor2(u[1], u[2], 0, 1, m12);
    int hl = det3_minors(u[0][2], l12, m12, u[1][2], l02, m02, u[2][2],
                         l01, m01, h);
    return exp_sign(hl, h);
}

int dl_orient3d(const double *a, const double *b, const double *c,
                const double *d)
{
    double bound, det = orient3d_filter(a, b, c, d, &bound);
    if (det > bound)
        return 1;
    if (-det > bound)
        return -1;
    if (bound == 0.0) /* every monomial has a zero factor: det is 0 */
        return 0;
    return dl_pred_orient3d_exact(a, b, c, d);
}

/* ---- insphere ---------------------------------------------------------
 * With A = a - e etc., la = |A|^2, and [XYZ] = det[X; Y; Z], the value
 *   E = la [BCD] - lb [ACD] + lc [ABD] - ld [ABC]  = -det4[A la; ...; D ld]
 * is positive when e is inside the sphere of the positively oriented abcd
 * (its coefficient in we is -orient3d(abcd)): raising e's lifted
 * coordinate moves e outside. For negatively oriented abcd the sign is
 * reversed, as with Shewchuk's insphere (whose sign is the opposite of
 * ours because his orient3d is). */

static inline double insphere_filter(const double *a, const double *b,
                                     const double *c, const double *d,
                                     const double *e, double *bound)
{
    double ax = a[0] - e[0], ay = a[1] - e[1], az = a[2] - e[2];
    double bx = b[0] - e[0], by = b[1] - e[1], bz = b[2] - e[2];
    double cx = c[0] - e[0], cy = c[1] - e[1], cz = c[2] - e[2];
    double dx = d[0] - e[0], dy = d[1] - e[1], dz = d[2] - e[2];
    double axby = ax * by, bxay = bx * ay, axcy = ax * cy, cxay = cx * ay;
    double axdy = ax * dy, dxay = dx * ay, bxcy = bx * cy, cxby = cx * by;
    double bxdy = bx * dy, dxby = dx * by, cxdy = cx * dy, dxcy = dx * cy;
    double ab = axby - bxay, ac = axcy - cxay, ad = axdy - dxay;
    double bc = bxcy - cxby, bd = bxdy - dxby, cd = cxdy - dxcy;
    double bcd = (bz * cd - cz * bd) + dz * bc;
    double acd = (az * cd - cz * ad) + dz * ac;
    double abd = (az * bd - bz * ad) + dz * ab;
    double abc = (az * bc - bz * ac) + cz * ab;
    double la = (ax * ax + ay * ay) + az * az;
    double lb = (bx * bx + by * by) + bz * bz;
    double lc = (cx * cx + cy * cy) + cz * cz;
    double ld = (dx * dx + dy * dy) + dz * dz;
    double det = (la * bcd - lb * acd) + (lc * abd - ld * abc);
    double pab = fabs(axby) + fabs(bxay), pac = fabs(axcy) + fabs(cxay);
    double pad = fabs(axdy) + fabs(dxay), pbc = fabs(bxcy) + fabs(cxby);
    double pbd = fabs(bxdy) + fabs(dxby), pcd = fabs(cxdy) + fabs(dxcy);
    double qbcd = (fabs(bz) * pcd + fabs(cz) * pbd) + fabs(dz) * pbc;
    double qacd = (fabs(az) * pcd + fabs(cz) * pad) + fabs(dz) * pac;
    double qabd = (fabs(az) * pbd + fabs(bz) * pad) + fabs(dz) * pab;
    double qabc = (fabs(az) * pbc + fabs(bz) * pac) + fabs(cz) * pab;
    double perm = (la * qbcd + lb * qacd) + (lc * qabd + ld * qabc);
    *bound = IS_BOUND * perm;
    return det;
}

/* E from exact differences: 4 terms of lift (6) x 3x3 (24). */
static int insphere_diff_sign(double u[4][3])
{
    const double *const p[4] = {u[0], u[1], u[2], u[3]};
    double t[4][L_D3], w[L_W], prod[L_LM(L_D3)];
    double bx[4 * L_LM(L_D3)], by[4 * L_LM(L_D3)];
    double *acc = bx, *nxt = by;
    int n[4], alen = 0;
    four_det3(p, t, n);
    for (int k = 0; k < 4; k++) {
        int wl = lift_exp(u[k], w);
        if (k & 1)
            exp_neg(n[k], t[k]);
        int pl = lift_mul(wl, w, n[k], t[k], prod);
        alen = exp_sum(alen, acc, pl, prod, nxt);
        double *sw = acc;
        acc = nxt;
        nxt = sw;
    }
    return exp_sign(alen, acc);
}

/* E from raw coordinates, valid whatever the differences:
 * det5[p w 1] = wa O(bcde) - wb O(acde) + wc O(abde) - wd O(abce)
 *             + we O(abcd) equals det4[A la; ...], so E = -det5. */
int dl_pred_insphere_raw(const double *a, const double *b, const double *c,
                         const double *d, const double *e)
{
    const double *const p[5] = {a, b, c, d, e};
    double o[L_O3], w[L_W], prod[L_LM(L_O3)];
    double bx[5 * L_LM(L_O3)], by[5 * L_LM(L_O3)];
    double *acc = bx, *nxt = by;
    int alen = 0;
    for (int k = 0; k < 5; k++) {
        const double *q[4];
        for (int i = 0, j = 0; i < 5; i++)
            if (i != k)
                q[j++] = p[i];
        int ol = orient3d_raw_exp(q[0], q[1], q[2], q[3], o);
        if (!(k & 1)) /* (-1)^k from det5, times -1 for E */
            exp_neg(ol, o);
        int wl = lift_exp(p[k], w);
        int pl = lift_mul(wl, w, ol, o, prod);
        alen = exp_sum(alen, acc, pl, prod, nxt);
        double *sw = acc;
        acc = nxt;
        nxt = sw;
    }
    return exp_sign(alen, acc);
}

int dl_pred_insphere_exact(const double *a, const double *b,
                           const double *c, const double *d,
                           const double *e)
{
    const double *const p[4] = {a, b, c, d};
    double u[4][3];
    if (!exact_diffs(p, 4, e, u))
        return dl_pred_insphere_raw(a, b, c, d, e);
    return insphere_diff_sign(u);
}

static inline int insphere_sign(const double *a, const double *b,
                                const double *c, const double *d,
                                const double *e)
{
    double bound, det = insphere_filter(a, b, c, d, e, &bound);
    if (det > bound)
        return 1;
    if (-det > bound)
        return -1;
    if (bound == 0.0)
        return 0;
    return dl_pred_insphere_exact(a, b, c, d, e);
}

int dl_insphere(const double *a, const double *b, const double *c,
                const double *d, const double *e)
{
    return insphere_sign(a, b, c, d, e);
}

/* ---- insphere against a prepared tet
 * With a as the origin (b' = b - a, ..., y = x - a) the insphere
 * determinant is -det4[b' |b'|^2; c' |c'|^2; d' |d'|^2; y |y|^2]
 * = -(o |y|^2 - y_x M_x + y_y M_y - y_z M_z), o = det[b'; c'; d'] expanded
 * along z as in orient3d_filter, M_j the 3x3 minor without column j,
 * expanded along the lift column. Roundings on a monomial's path: o 8,
 * |y|^2 5 (lift), their product 1, two sums 2; g_j y_j: lift 5, 2x2 minor 4,
 * product 1, two sums 2, the leaf y_j 1 and the product 1, two sums 2:
 * n = 16 on both, IS_BOUND, with the permanent taken on the same trees. */
static double lifted_minor(const double l[3], const double *u,
                           const double *v, const double *w, int i, int j,
                           double *perm)
{
    double vw = v[i] * w[j], wv = w[i] * v[j];
    double uw = u[i] * w[j], wu = w[i] * u[j];
    double uv = u[i] * v[j], vu = v[i] * u[j];
    *perm = (l[0] * (fabs(vw) + fabs(wv)) + l[1] * (fabs(uw) + fabs(wu)))
          + l[2] * (fabs(uv) + fabs(vu));
    return (l[0] * (vw - wv) - l[1] * (uw - wu)) + l[2] * (uv - vu);
}

void dl_sphere_init(dl_sphere *s, const double *a, const double *b,
                    const double *c, const double *d)
{
    double u[3], v[3], w[3];
    for (int k = 0; k < 3; k++) {
        s->a[k] = a[k];
        u[k] = b[k] - a[k];
        v[k] = c[k] - a[k];
        w[k] = d[k] - a[k];
    }
    double vw = v[0] * w[1], wv = w[0] * v[1];
    double uw = u[0] * w[1], wu = w[0] * u[1];
    double uv = u[0] * v[1], vu = v[0] * u[1];
    s->o = (u[2] * (vw - wv) - v[2] * (uw - wu)) + w[2] * (uv - vu);
    s->op = (fabs(u[2]) * (fabs(vw) + fabs(wv)) +
             fabs(v[2]) * (fabs(uw) + fabs(wu))) +
            fabs(w[2]) * (fabs(uv) + fabs(vu));
    double l[3] = {(u[0] * u[0] + u[1] * u[1]) + u[2] * u[2],
                   (v[0] * v[0] + v[1] * v[1]) + v[2] * v[2],
                   (w[0] * w[0] + w[1] * w[1]) + w[2] * w[2]};
    s->g[0] = -lifted_minor(l, u, v, w, 1, 2, &s->gp[0]);
    s->g[1] = lifted_minor(l, u, v, w, 0, 2, &s->gp[1]);
    s->g[2] = -lifted_minor(l, u, v, w, 0, 1, &s->gp[2]);
}

int dl_sphere_side(const dl_sphere *s, const double *x)
{
    double y0 = x[0] - s->a[0], y1 = x[1] - s->a[1], y2 = x[2] - s->a[2];
    double yy = (y0 * y0 + y1 * y1) + y2 * y2;
    double q = (s->o * yy + s->g[0] * y0) + (s->g[1] * y1 + s->g[2] * y2);
    double perm = (s->op * yy + s->gp[0] * fabs(y0)) +
                  (s->gp[1] * fabs(y1) + s->gp[2] * fabs(y2));
    double bound = IS_BOUND * perm;
    if (q > bound)
        return -1;
    if (-q > bound)
        return 1;
    return 0;
}

/* Symbolic perturbation (Devillers and Teillaud 2011, as in CGAL's
 * Delaunay_triangulation_3::side_of_oriented_sphere with perturb=true):
 * the lifted coordinate of the point of lexicographic rank r (0 = least)
 * is raised by eps^(5-r), so the greatest point's perturbation dominates.
 * E is linear in each lift and the coefficient of wv is the orientation of
 * abcd with e put in place of v (for v = e: -orient3d(abcd) < 0), hence
 * the first nonzero of these, walking from the greatest point, is the
 * sign of the perturbed E. */
int dl_insphere_sos(const double *a, const double *b, const double *c,
                    const double *d, const double *e)
{
    int s = insphere_sign(a, b, c, d, e);
    if (s != 0)
        return s;
    const double *const p[5] = {a, b, c, d, e};
    int ord[5] = {0, 1, 2, 3, 4};
    for (int i = 1; i < 5; i++) /* stable insertion sort by dl_lex_cmp */
        for (int j = i; j > 0 && dl_lex_cmp(p[ord[j - 1]], p[ord[j]]) > 0;
             j--) {
            int t = ord[j];
            ord[j] = ord[j - 1];
            ord[j - 1] = t;
        }
    for (int i = 4; i >= 0; i--) {
        int o = 0;
        switch (ord[i]) {
        case 4: return -1;
        case 3: o = dl_orient3d(a, b, c, e); break;
        case 2: o = dl_orient3d(a, b, e, d); break;
        case 1: o = dl_orient3d(a, e, c, d); break;
        default: o = dl_orient3d(e, b, c, d); break;
        }
        if (o != 0)
            return o;
    }
    return -1; /* not reached: e is among the five */
}

/* ---- 2D orientation on a coordinate plane ----------------------------
 * (q-p) x (r-p) on the axes (i, j): +1 when p, q, r turn counterclockwise
 * in the (i, j) plane. */
static int orient2d_proj(const double *p, const double *q, const double *r,
                         int i, int j)
{
    double l = (q[i] - p[i]) * (r[j] - p[j]);
    double rt = (q[j] - p[j]) * (r[i] - p[i]);
    double det = l - rt, bound = O2_BOUND * (fabs(l) + fabs(rt));
    if (det > bound)
        return 1;
    if (-det > bound)
        return -1;
    if (bound == 0.0)
        return 0;
    /* det3[x_i x_j 1] = m(q,r) - m(p,r) + m(p,q) */
    double m1[L_M2], m2[L_M2], m3[L_M2], s[2 * L_M2], h[L_O2];
    int l1 = minor2(q, r, i, j, m1);
    int l2 = minor2(r, p, i, j, m2);
    int l3 = minor2(p, q, i, j, m3);
    int ls = exp_sum(l1, m1, l2, m2, s);
    return exp_sign(exp_sum(ls, s, l3, m3, h), h);
}

/* CGAL's coplanar_orientation order: xy, then yz, then xz. A plane with a
 * nonzero z normal component makes every non-collinear triple of it
 * nonzero on xy, so all triples of one plane use the same projection. */
int dl_orient_coplanar(const double *p, const double *q, const double *r)
{
    int s = orient2d_proj(p, q, r, 0, 1);
    if (s != 0)
        return s;
    s = orient2d_proj(p, q, r, 1, 2);
    if (s != 0)
        return s;
    return orient2d_proj(p, q, r, 0, 2);
}

/* ---- In-circle of coplanar points -------------------------------------
 * With A = a - p etc., the vector V = |A|^2 (B x C) + |B|^2 (C x A)
 * + |C|^2 (A x B) is, for coplanar points, lambda * n where lambda is the
 * 2D in-circle determinant in orthonormal plane coordinates (positive when
 * p is inside for abc counterclockwise about n). So on any axis k with
 * N_k != 0, N = (b-a) x (c-a), sign(V_k) * sign(N_k) is +1 when p is
 * inside the circle through a, b, c, -1 outside, 0 on it. V_k is a 2D
 * in-circle on the coordinate plane (i, j) = (k+1, k+2) whose lifted
 * coordinate is the full 3D squared distance: projecting the points and
 * lifting in 2D would be wrong, since projection turns the circle into an
 * ellipse. */

static double incircle_filter(const double *a, const double *b,
                              const double *c, const double *p, int i,
                              int j, double *bound)
{
    double A[3], B[3], C[3];
    for (int k = 0; k < 3; k++) {
        A[k] = a[k] - p[k];
        B[k] = b[k] - p[k];
        C[k] = c[k] - p[k];
    }
    double bicj = B[i] * C[j], cibj = C[i] * B[j];
    double ciaj = C[i] * A[j], aicj = A[i] * C[j];
    double aibj = A[i] * B[j], biaj = B[i] * A[j];
    double la = (A[i] * A[i] + A[j] * A[j]) + A[3 - i - j] * A[3 - i - j];
    double lb = (B[i] * B[i] + B[j] * B[j]) + B[3 - i - j] * B[3 - i - j];
    double lc = (C[i] * C[i] + C[j] * C[j]) + C[3 - i - j] * C[3 - i - j];
    double det = (la * (bicj - cibj) + lb * (ciaj - aicj))
               + lc * (aibj - biaj);
    double perm = (la * (fabs(bicj) + fabs(cibj))
                   + lb * (fabs(ciaj) + fabs(aicj)))
                + lc * (fabs(aibj) + fabs(biaj));
    *bound = IC_BOUND * perm;
    return det;
}

/* Raw form for coplanar points: det4[x_i x_j w 1] over rows a, b, c, p
 * (w = 3D |x|^2) = wa o2(b,c,p) - wb o2(a,c,p) + wc o2(a,b,p)
 * - wp o2(a,b,c), which equals V_k because the dropped coordinate is an
 * affine function of the kept ones on the plane. */
static int incircle_raw_sign(const double *a, const double *b,
                             const double *c, const double *p, int i, int j)
{
    const double *const pt[4] = {a, b, c, p};
    double m[6][L_M2], o[L_O2], s[2 * L_M2], w[L_W], prod[L_LM(L_O2)];
    double bx[4 * L_LM(L_O2)], by[4 * L_LM(L_O2)];
    double *acc = bx, *nxt = by;
    int ml[6], alen = 0;
    static const int pr[6][2] = {{0,1},{0,2},{0,3},{1,2},{1,3},{2,3}};
    /* o2 of the rows without k: m(q,r) - m(p,r) + m(p,q) */
    static const int tri[4][3] = {{5, 4, 3}, {5, 2, 1}, {4, 2, 0},
                                  {3, 1, 0}};
    for (int k = 0; k < 6; k++)
        ml[k] = minor2(pt[pr[k][0]], pt[pr[k][1]], i, j, m[k]);
    for (int k = 0; k < 4; k++) {
        const int *t = tri[k];
        exp_neg(ml[t[1]], m[t[1]]);
        int sl = exp_sum(ml[t[0]], m[t[0]], ml[t[1]], m[t[1]], s);
        exp_neg(ml[t[1]], m[t[1]]);
        int ol = exp_sum(sl, s, ml[t[2]], m[t[2]], o);
        if (k & 1)
            exp_neg(ol, o);
        int wl = lift_exp(pt[k], w);
        int pl = lift_mul(wl, w, ol, o, prod);
        alen = exp_sum(alen, acc, pl, prod, nxt);
        double *sw = acc;
        acc = nxt;
        nxt = sw;
    }
    return exp_sign(alen, acc);
}

static int incircle_proj_sign(const double *a, const double *b,
                              const double *c, const double *p, int i,
                              int j)
{
    double bound, det = incircle_filter(a, b, c, p, i, j, &bound);
    if (det > bound)
        return 1;
    if (-det > bound)
        return -1;
    if (bound == 0.0)
        return 0;
    return incircle_raw_sign(a, b, c, p, i, j);
}

int dl_pred_incircle_coplanar(const double *a, const double *b,
                              const double *c, const double *p)
{
    double u[3], v[3];
    for (int k = 0; k < 3; k++) {
        u[k] = b[k] - a[k];
        v[k] = c[k] - a[k];
    }
    double n[3] = {fabs(u[1] * v[2] - u[2] * v[1]),
                   fabs(u[2] * v[0] - u[0] * v[2]),
                   fabs(u[0] * v[1] - u[1] * v[0])};
    /* the best conditioned axis first; the exact sign decides */
    int k0 = n[0] >= n[1] ? (n[0] >= n[2] ? 0 : 2) : (n[1] >= n[2] ? 1 : 2);
    for (int t = 0; t < 3; t++) {
        int k = (k0 + t) % 3, i = (k + 1) % 3, j = (k + 2) % 3;
        int s = orient2d_proj(a, b, c, i, j);
        if (s != 0)
            return s * incircle_proj_sign(a, b, c, p, i, j);
    }
    return 0; /* abc collinear: outside the contract */
}

/* Ties as in CGAL's coplanar_side_of_bounded_circle with perturb=true: the
 * same lifted-coordinate perturbation as dl_insphere_sos restricted to the
 * plane; the coefficient of wv is the barycentric coordinate of p for v,
 * whose sign is o * local below; for v = p it is -1. */
int dl_incircle_sos(const double *a, const double *b, const double *c,
                    const double *p)
{
    int s = dl_pred_incircle_coplanar(a, b, c, p);
    if (s != 0)
        return s;
    const double *const pt[4] = {a, b, c, p};
    int ord[4] = {0, 1, 2, 3};
    for (int i = 1; i < 4; i++)
        for (int j = i; j > 0 && dl_lex_cmp(pt[ord[j - 1]], pt[ord[j]]) > 0;
             j--) {
            int t = ord[j];
            ord[j] = ord[j - 1];
            ord[j - 1] = t;
        }
    int local = dl_orient_coplanar(a, b, c);
    for (int i = 3; i >= 0; i--) {
        int o = 0;
        switch (ord[i]) {
        case 3: return -1;
        case 2: o = dl_orient_coplanar(a, b, p); break;
        case 1: o = dl_orient_coplanar(a, p, c); break;
        default: o = dl_orient_coplanar(p, b, c); break;
        }
        if (o != 0)
            return o * local;
    }
    return -1;
}

int dl_lex_cmp(const double *a, const double *b)
{
    for (int i = 0; i < 3; i++) {
        if (a[i] < b[i])
            return -1;
        if (a[i] > b[i])
            return 1;
    }
    return 0;
}
