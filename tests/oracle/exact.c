/* exact.c: the oracle's exact predicates (see exact.h). The GMP path turns
 * every double into an integer times a common power of two 2^-S, chosen per
 * call from the smallest exponent present, so differences, products and
 * determinants are exact integers whose sign is the answer (the scaling is
 * positive and the predicates are homogeneous). */
#include <float.h>
#include <math.h>

#include <gmp.h>

#include "exact.h"

/* Filter thresholds, relative to the permanent (the same expression with
 * every term made positive). Shewchuk's first-stage bounds are 1.6e-15
 * (orient3d) and 3.6e-15 (insphere) for the same evaluation order; these
 * are 60 to 300 times looser, so a filter answer is never wrong. */
#define ORIENT_REL 1e-13
#define INSPHERE_REL 1e-12
/* Below this permanent, underflow could spoil the analysis: go exact. */
#define TINY_PERM 1e-280

/* S such that x * 2^S is an integer for every coordinate of the pts. */
static int common_scale(const double *const *pts, int npts)
{
    int smin = 0;
    for (int i = 0; i < npts; i++) {
        for (int j = 0; j < 3; j++) {
            int e;
            if (pts[i][j] == 0.0)
                continue;
            frexp(pts[i][j], &e);
            if (e - 53 < smin)
                smin = e - 53;
        }
    }
    return -smin;
}

/* z = x * 2^S exactly (x = m 2^e with m in [0.5,1): m 2^53 is an integer
 * and e - 53 + S >= 0 by the choice of S). */
static void to_mpz(mpz_t z, double x, int s)
{
    int e;
    double m;
    if (x == 0.0) {
        mpz_set_ui(z, 0);
        return;
    }
    m = frexp(x, &e);
    mpz_set_d(z, ldexp(m, 53));
    mpz_mul_2exp(z, z, (mp_bitcnt_t)(e - 53 + s));
}

/* r = det[u; v; w] (r distinct from the inputs). */
static void det3_mpz(mpz_t r, mpz_t *u, mpz_t *v, mpz_t *w, mpz_t t)
{
    mpz_mul(t, v[1], w[2]);
    mpz_submul(t, v[2], w[1]);
    mpz_mul(r, u[0], t);
    mpz_mul(t, v[2], w[0]);
    mpz_submul(t, v[0], w[2]);
    mpz_addmul(r, u[1], t);
    mpz_mul(t, v[0], w[1]);
    mpz_submul(t, v[1], w[0]);
    mpz_addmul(r, u[2], t);
}

/* Rows q[i] - origin as exact integers at scale s (n rows of 3). */
static void diff_rows(mpz_t (*rows)[3], const double *const *q, int n,
                      const double *origin, int s, mpz_t t)
{
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < 3; j++) {
            to_mpz(rows[i][j], q[i][j], s);
            to_mpz(t, origin[j], s);
            mpz_sub(rows[i][j], rows[i][j], t);
        }
    }
}

int ox_orient3d_gmp(const double *a, const double *b, const double *c,
                    const double *d)
{
    const double *pts[4] = {a, b, c, d};
    int s = common_scale(pts, 4), sign;
    mpz_t rows[3][3], r, t;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            mpz_init(rows[i][j]);
    mpz_init(r);
    mpz_init(t);
    diff_rows(rows, pts + 1, 3, a, s, t);
    det3_mpz(r, rows[0], rows[1], rows[2], t);
    sign = mpz_sgn(r);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            mpz_clear(rows[i][j]);
    mpz_clear(r);
    mpz_clear(t);
    return sign;
}

/* det of the 4x4 [x_i - e, |x_i - e|^2] expanded along the lift column:
 * -la det[B;C;D] + lb det[A;C;D] - lc det[A;B;D] + ld det[A;B;C]. It is
 * negative when e is inside the sphere of a positively oriented (our
 * convention) abcd: checked on a unit tet by test_oracle. */
int ox_insphere_gmp(const double *a, const double *b, const double *c,
                    const double *d, const double *e)
{
    const double *pts[5] = {a, b, c, d, e};
    int s = common_scale(pts, 5), sign;
    static const int minor[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3},
                                    {0, 1, 2}};
    mpz_t rows[4][3], lift, m, acc, t;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++)
            mpz_init(rows[i][j]);
    mpz_init(lift);
    mpz_init(m);
    mpz_init(acc);
    mpz_init(t);
    diff_rows(rows, pts, 4, e, s, t);
    for (int i = 0; i < 4; i++) {
        mpz_mul(lift, rows[i][0], rows[i][0]);
        mpz_addmul(lift, rows[i][1], rows[i][1]);
        mpz_addmul(lift, rows[i][2], rows[i][2]);
        det3_mpz(m, rows[minor[i][0]], rows[minor[i][1]], rows[minor[i][2]],
                 t);
        if (i % 2 == 0)
            mpz_submul(acc, lift, m);
        else
            mpz_addmul(acc, lift, m);
    }
    sign = -mpz_sgn(acc);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++)
            mpz_clear(rows[i][j]);
    mpz_clear(lift);
    mpz_clear(m);
    mpz_clear(acc);
    mpz_clear(t);
    return sign;
}

int ox_orient3d(const double *a, const double *b, const double *c,
                const double *d)
{
    double u[3], v[3], w[3], det, perm;
    for (int j = 0; j < 3; j++) {
        u[j] = b[j] - a[j];
        v[j] = c[j] - a[j];
        w[j] = d[j] - a[j];
    }
    det = u[0] * (v[1] * w[2] - v[2] * w[1])
        + u[1] * (v[2] * w[0] - v[0] * w[2])
        + u[2] * (v[0] * w[1] - v[1] * w[0]);
    perm = fabs(u[0]) * (fabs(v[1] * w[2]) + fabs(v[2] * w[1]))
         + fabs(u[1]) * (fabs(v[2] * w[0]) + fabs(v[0] * w[2]))
         + fabs(u[2]) * (fabs(v[0] * w[1]) + fabs(v[1] * w[0]));
    if (isfinite(det) && isfinite(perm) && perm > TINY_PERM) {
        double bound = ORIENT_REL * perm;
        if (det > bound)
            return 1;
        if (det < -bound)
            return -1;
    }
    return ox_orient3d_gmp(a, b, c, d);
}

/* 3x3 minor of rows p, q, r (x, y, z columns) and its permanent. */
static double minor3(const double *p, const double *q, const double *r,
                     double *perm)
{
    double m = p[0] * (q[1] * r[2] - q[2] * r[1])
             - p[1] * (q[0] * r[2] - q[2] * r[0])
             + p[2] * (q[0] * r[1] - q[1] * r[0]);
    *perm = fabs(p[0]) * (fabs(q[1] * r[2]) + fabs(q[2] * r[1]))
          + fabs(p[1]) * (fabs(q[0] * r[2]) + fabs(q[2] * r[0]))
          + fabs(p[2]) * (fabs(q[0] * r[1]) + fabs(q[1] * r[0]));
    return m;
}

int ox_insphere(const double *a, const double *b, const double *c,
                const double *d, const double *e)
{
    const double *pts[4] = {a, b, c, d};
    double r[4][3], lift[4], det = 0.0, perm = 0.0;
    static const int minor[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3},
                                    {0, 1, 2}};
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 3; j++)
            r[i][j] = pts[i][j] - e[j];
        lift[i] = r[i][0] * r[i][0] + r[i][1] * r[i][1] + r[i][2] * r[i][2];
    }
    for (int i = 0; i < 4; i++) {
        double mp, m = minor3(r[minor[i][0]], r[minor[i][1]],
                              r[minor[i][2]], &mp);
        det += (i % 2 == 0 ? -lift[i] : lift[i]) * m;
        perm += lift[i] * mp;
    }
    if (isfinite(det) && isfinite(perm) && perm > TINY_PERM) {
        double bound = INSPHERE_REL * perm;
        if (det > bound)
            return -1;
        if (det < -bound)
            return 1;
    }
    return ox_insphere_gmp(a, b, c, d, e);
}

static long double norm3l(const long double *v)
{
    return sqrtl(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static void cross3l(const long double *u, const long double *v,
                    long double *r)
{
    r[0] = u[1] * v[2] - u[2] * v[1];
    r[1] = u[2] * v[0] - u[0] * v[2];
    r[2] = u[0] * v[1] - u[1] * v[0];
}

/* Largest distance from ctr to the four vertices. */
static long double far_vertex(const long double *ctr, const double *const *p)
{
    long double r2 = 0.0L;
    for (int i = 0; i < 4; i++) {
        long double s = 0.0L;
        for (int j = 0; j < 3; j++) {
            long double t = ctr[j] - (long double)p[i][j];
            s += t * t;
        }
        if (s > r2)
            r2 = s;
    }
    return sqrtl(r2);
}

/* Writes the ball (c + pad) to ctr/rad, padding for the double roundings of
 * the centre and radius. */
static void emit_ball(const long double *c, long double r, long double pad,
                      double ctr[3], double *rad)
{
    long double cmax = 0.0L;
    for (int j = 0; j < 3; j++) {
        ctr[j] = (double)c[j];
        if (fabsl(c[j]) > cmax)
            cmax = fabsl(c[j]);
    }
    *rad = (double)((r + 2.0L * pad) * (1.0L + 1e-9L)
                    + 8.0L * DBL_EPSILON * cmax);
}

/* Exact circumcentre a + N / (2 U.(VxW)) with N = |U|^2 VxW + |V|^2 WxU +
 * |W|^2 UxV, rounded once to double. */
static int exact_ball(const double *const *p, double ctr[3], double *rad)
{
    int s = common_scale(p, 4), rc = 0;
    mpz_t rows[3][3], cr[3][3], len[3], num, den, t;
    mpq_t q;
    long double c[3], xmax = 0.0L;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            mpz_init(rows[i][j]);
            mpz_init(cr[i][j]);
        }
        mpz_init(len[i]);
    }
    mpz_init(num);
    mpz_init(den);
    mpz_init(t);
    mpq_init(q);
    diff_rows(rows, p + 1, 3, p[0], s, t);
    for (int i = 0; i < 3; i++) {
        /* cr[i] = rows[i+1] x rows[i+2], the cofactor column of row i */
        mpz_t *v = rows[(i + 1) % 3], *w = rows[(i + 2) % 3];
        for (int j = 0; j < 3; j++) {
            mpz_mul(cr[i][j], v[(j + 1) % 3], w[(j + 2) % 3]);
            mpz_submul(cr[i][j], v[(j + 2) % 3], w[(j + 1) % 3]);
        }
        mpz_mul(len[i], rows[i][0], rows[i][0]);
        mpz_addmul(len[i], rows[i][1], rows[i][1]);
        mpz_addmul(len[i], rows[i][2], rows[i][2]);
    }
    det3_mpz(den, rows[0], rows[1], rows[2], t);
    mpz_mul_2exp(den, den, 1);
    if (mpz_sgn(den) == 0) {
        rc = -1;
        goto done;
    }
    for (int j = 0; j < 3; j++) {
        mpz_mul(num, len[0], cr[0][j]);
        mpz_addmul(num, len[1], cr[1][j]);
        mpz_addmul(num, len[2], cr[2][j]);
        mpq_set_num(q, num);
        mpq_set_den(q, den);
        mpq_canonicalize(q);
        mpq_div_2exp(q, q, (mp_bitcnt_t)s);
        double x = mpq_get_d(q);
        c[j] = (long double)p[0][j] + (long double)x;
        if (fabs(x) > xmax)
            xmax = fabs(x);
    }
    emit_ball(c, far_vertex(c, p), 4.0L * DBL_EPSILON * xmax, ctr, rad);
done:
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            mpz_clear(rows[i][j]);
            mpz_clear(cr[i][j]);
        }
        mpz_clear(len[i]);
    }
    mpz_clear(num);
    mpz_clear(den);
    mpz_clear(t);
    mpq_clear(q);
    return rc;
}

/* Long double circumcentre with an a-posteriori bound on its error: for
 * A x = y (A = 2 [u; v; w], y = |rows|^2), |x - x*| <= |A^-1| |A x - y|
 * with |A^-1| <= |adj A|_F / |det A|; rows and residuals carry rounding
 * terms of 64 ulps. Too flat (error not small against r): exact path. */
int ox_search_ball(const double *a, const double *b, const double *c,
                   const double *d, double ctr[3], double *rad)
{
    const double *p[4] = {a, b, c, d};
    long double row[3][3], cr[3][3], len[3], x[3], cc[3];
    long double det = 0.0L, dperm = 0.0L, res2 = 0.0L, adj2 = 0.0L;
    const long double eps = 64.0L * LDBL_EPSILON;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            row[i][j] = (long double)p[i + 1][j] - (long double)a[j];
    for (int i = 0; i < 3; i++) {
        cross3l(row[(i + 1) % 3], row[(i + 2) % 3], cr[i]);
        len[i] = row[i][0] * row[i][0] + row[i][1] * row[i][1]
               + row[i][2] * row[i][2];
        adj2 += cr[i][0] * cr[i][0] + cr[i][1] * cr[i][1]
              + cr[i][2] * cr[i][2];
    }
    for (int j = 0; j < 3; j++) {
        det += row[0][j] * cr[0][j];
        dperm += fabsl(row[0][j]) * (fabsl(row[1][(j + 1) % 3]
                 * row[2][(j + 2) % 3]) + fabsl(row[1][(j + 2) % 3]
                 * row[2][(j + 1) % 3]));
    }
    if (!(fabsl(det) > 1e-6L * dperm))
        return exact_ball(p, ctr, rad);
    for (int j = 0; j < 3; j++)
        x[j] = (len[0] * cr[0][j] + len[1] * cr[1][j] + len[2] * cr[2][j])
             / (2.0L * det);
    for (int i = 0; i < 3; i++) {
        long double ax = 2.0L * (row[i][0] * x[0] + row[i][1] * x[1]
                                 + row[i][2] * x[2]);
        long double r = fabsl(ax - len[i])
                      + eps * (2.0L * norm3l(row[i]) * norm3l(x) + len[i]);
        res2 += r * r;
    }
    /* |adj(2 rows)|_F / |det(2 rows)| = 4 |cr|_F / (8 |det|) */
    long double err = sqrtl(res2) * sqrtl(adj2) / (2.0L * fabsl(det))
                    * (1.0L + 1e-6L);
    for (int j = 0; j < 3; j++)
        cc[j] = (long double)a[j] + x[j];
    long double r = far_vertex(cc, p);
    if (!(err < 1e-6L * r) || !isfinite((double)r))
        return exact_ball(p, ctr, rad);
    emit_ball(cc, r, err + eps * norm3l(x), ctr, rad);
    return 0;
}
