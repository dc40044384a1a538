/* test_quality.c: tet shape measures and mesh accumulation (quality.h),
 * checked against independent formulas evaluated in long double:
 * dihedral angles by projecting the two faces onto the plane normal to
 * their edge, volume by the Cayley-Menger determinant, circumradius by
 * Crelle's formula from the products of opposite edges. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "quality.h"
#include "testhelp.h"

#define DEG (180.0L / 3.14159265358979323846264338327950288L)

typedef struct oracle {
    long double min_dih, max_dih, volume, rho, shortest;
} oracle;

static long double dotl(const long double *u, const long double *v)
{
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

static void crossl(const long double *u, const long double *v, long double *r)
{
    r[0] = u[1] * v[2] - u[2] * v[1];
    r[1] = u[2] * v[0] - u[0] * v[2];
    r[2] = u[0] * v[1] - u[1] * v[0];
}

/* Angle at edge (i, j) between the faces through k and through l. */
static long double dihedral_proj(const double *p[4], int i, int j, int k,
                                 int l)
{
    long double e[3], u[3], v[3], c[3];
    for (int m = 0; m < 3; m++) {
        e[m] = (long double)p[j][m] - p[i][m];
        u[m] = (long double)p[k][m] - p[i][m];
        v[m] = (long double)p[l][m] - p[i][m];
    }
    long double ee = dotl(e, e), ue = dotl(u, e) / ee, ve = dotl(v, e) / ee;
    for (int m = 0; m < 3; m++) {
        u[m] -= ue * e[m];
        v[m] -= ve * e[m];
    }
    crossl(u, v, c);
    return atan2l(sqrtl(dotl(c, c)), dotl(u, v)) * DEG;
}

static long double dist2l(const double *a, const double *b)
{
    long double s = 0;
    for (int m = 0; m < 3; m++) {
        long double d = (long double)a[m] - b[m];
        s += d * d;
    }
    return s;
}

/* Determinant of a 5x5 matrix by Gaussian elimination, partial pivoting. */
static long double det5(long double a[5][5])
{
    long double det = 1;
    for (int c = 0; c < 5; c++) {
        int piv = c;
        for (int r = c + 1; r < 5; r++)
            if (fabsl(a[r][c]) > fabsl(a[piv][c]))
                piv = r;
        if (a[piv][c] == 0)
            return 0;
        if (piv != c) {
            for (int k = 0; k < 5; k++) {
                long double t = a[c][k];
                a[c][k] = a[piv][k];
                a[piv][k] = t;
            }
            det = -det;
        }
        det *= a[c][c];
        for (int r = c + 1; r < 5; r++) {
            long double f = a[r][c] / a[c][c];
            for (int k = c; k < 5; k++)
                a[r][k] -= f * a[c][k];
        }
    }
    return det;
}

static void compute_oracle(const double *a, const double *b, const double *c,
                           const double *d, oracle *o)
{
    const double *p[4] = { a, b, c, d };
    static const int edge[6][4] = { {0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                    {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1} };
    o->min_dih = 1e9L;
    o->max_dih = -1e9L;
    for (int e = 0; e < 6; e++) {
        long double t = dihedral_proj(p, edge[e][0], edge[e][1], edge[e][2],
                                      edge[e][3]);
        o->min_dih = t < o->min_dih ? t : o->min_dih;
        o->max_dih = t > o->max_dih ? t : o->max_dih;
    }
    long double m[5][5], d2[4][4];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            d2[i][j] = dist2l(p[i], p[j]);
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++)
            m[i][j] = (i == 0 || j == 0) ? (i == j ? 0 : 1)
                                         : d2[i - 1][j - 1];
    long double v2 = det5(m) / 288.0L, u[3], w[3], x[3], n[3];
    for (int k = 0; k < 3; k++) {
        u[k] = (long double)b[k] - a[k];
        w[k] = (long double)c[k] - a[k];
        x[k] = (long double)d[k] - a[k];
    }
    crossl(w, x, n);
    long double vol = sqrtl(v2 > 0 ? v2 : 0);
    o->volume = dotl(u, n) < 0 ? -vol : vol;
    long double pa = sqrtl(d2[0][1] * d2[2][3]);
    long double pb = sqrtl(d2[0][2] * d2[1][3]);
    long double pc = sqrtl(d2[0][3] * d2[1][2]);
    long double h = (pa + pb + pc) * (pa + pb - pc) * (pa - pb + pc)
                    * (-pa + pb + pc);
    o->rho = sqrtl(h > 0 ? h : 0) / (24.0L * vol);
    long double s = 1e300L;
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++)
            s = d2[i][j] < s ? d2[i][j] : s;
    o->shortest = sqrtl(s);
    o->rho /= o->shortest;
}

static int close_to(double got, long double want, double abs_tol,
                    double rel_tol)
{
    long double d = fabsl((long double)got - want);
    return d <= abs_tol + rel_tol * fabsl(want);
}

/* Deterministic uniform numbers in [0, 1) (a 64-bit LCG, top 53 bits). */
static uint64_t lcg_state = 88172645463325252ULL;
static double urand(void)
{
    lcg_state = lcg_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(lcg_state >> 11) * 0x1p-53;
}

static void check_against_oracle(const char *what, const double *a,
                                 const double *b, const double *c,
                                 const double *d, double ang_tol)
{
    dl_tetq q;
    oracle o;
    dl_tet_quality(a, b, c, d, &q);
    compute_oracle(a, b, c, d, &o);
    CHECK(close_to(q.min_dihedral, o.min_dih, ang_tol, 1e-9),
          "%s: min dihedral %.17g, oracle %.17Lg", what, q.min_dihedral,
          o.min_dih);
    CHECK(close_to(q.max_dihedral, o.max_dih, ang_tol, 1e-9),
          "%s: max dihedral %.17g, oracle %.17Lg", what, q.max_dihedral,
          o.max_dih);
    CHECK(dl_tet_min_dihedral(a, b, c, d) == q.min_dihedral,
          "%s: dl_tet_min_dihedral %.17g != quality %.17g", what,
          dl_tet_min_dihedral(a, b, c, d), q.min_dihedral);
}

static void test_regular(void)
{
    double a[3] = { 1, 1, 1 }, b[3] = { 1, -1, -1 }, c[3] = { -1, 1, -1 };
    double d[3] = { -1, -1, 1 };
    dl_tetq q;
    dl_tet_quality(a, b, c, d, &q);
    if (q.volume < 0) { /* make it positive by swapping c and d */
        dl_tet_quality(a, b, d, c, &q);
    }
    double want = acos(1.0 / 3.0) * 180.0 / 3.14159265358979323846;
    CHECK(fabs(q.min_dihedral - want) < 1e-12, "regular min %.17g, want %.17g",
          q.min_dihedral, want);
    CHECK(fabs(q.max_dihedral - want) < 1e-12, "regular max %.17g, want %.17g",
          q.max_dihedral, want);
    CHECK(fabs(want - 70.528779365509308) < 1e-12, "acos(1/3) = %.17g", want);
    CHECK(fabs(q.sigma_norm - 1.0) < 1e-14, "regular sigma_norm %.17g",
          q.sigma_norm);
    CHECK(fabs(q.rho - sqrt(6.0) / 4.0) < 1e-14, "regular rho %.17g", q.rho);
    CHECK(fabs(q.volume - 8.0 / 3.0) < 1e-14, "regular volume %.17g",
          q.volume);
    CHECK(fabs(DL_SIGMA_REGULAR - 1.0 / (6.0 * sqrt(2.0))) < 1e-16,
          "DL_SIGMA_REGULAR %.17g", DL_SIGMA_REGULAR);
}

static void test_corner(void)
{
    double o[3] = { 0, 0, 0 }, x[3] = { 1, 0, 0 }, y[3] = { 0, 1, 0 };
    double z[3] = { 0, 0, 1 };
    dl_tetq q;
    dl_tet_quality(o, x, y, z, &q);
    /* faces at the origin meet at 90 degrees; the slanted face x+y+z = 1
     * meets each coordinate plane at acos(1/sqrt(3)) */
    double slant = acos(1.0 / sqrt(3.0)) * 180.0 / 3.14159265358979323846;
    CHECK(fabs(q.min_dihedral - slant) < 1e-12, "corner min %.17g, want "
          "%.17g", q.min_dihedral, slant);
    CHECK(fabs(q.max_dihedral - 90.0) < 1e-12, "corner max %.17g",
          q.max_dihedral);
    CHECK(fabs(q.volume - 1.0 / 6.0) < 1e-16, "corner volume %.17g",
          q.volume);
    CHECK(fabs(q.sigma - 1.0 / 6.0) < 1e-16, "corner sigma %.17g", q.sigma);
    CHECK(fabs(q.sigma_norm - sqrt(2.0)) < 1e-14, "corner sigma_norm %.17g",
          q.sigma_norm);
    CHECK(fabs(q.rho - sqrt(3.0) / 2.0) < 1e-14, "corner rho %.17g", q.rho);
    check_against_oracle("corner", o, x, y, z, 1e-12);
}

static void test_random_vs_oracle(void)
{
    int bad = 0;
    for (int t = 0; t < 2000; t++) {
        double p[4][3];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 3; j++)
                p[i][j] = urand() * 2 - 1;
        dl_tetq q;
        oracle o;
        dl_tet_quality(p[0], p[1], p[2], p[3], &q);
        compute_oracle(p[0], p[1], p[2], p[3], &o);
        /* Cayley-Menger loses digits on thin tets; keep the oracle honest */
        if (fabsl(o.volume) < 1e-3L)
            continue;
        int ok = close_to(q.min_dihedral, o.min_dih, 1e-9, 1e-10)
                 && close_to(q.max_dihedral, o.max_dih, 1e-9, 1e-10)
                 && close_to(q.volume, o.volume, 1e-15, 1e-9)
                 && close_to(q.rho, o.rho, 0, 1e-9)
                 && close_to(q.sigma, o.volume / (o.shortest * o.shortest
                                                  * o.shortest), 1e-15, 1e-9)
                 && close_to(q.sigma_norm, q.sigma / DL_SIGMA_REGULAR, 0,
                             1e-15)
                 && dl_tet_min_dihedral(p[0], p[1], p[2], p[3])
                    == q.min_dihedral;
        if (!ok && bad++ < 5)
            CHECK(ok, "random tet %d: min %.17g/%.17Lg max %.17g/%.17Lg vol "
                  "%.17g/%.17Lg rho %.17g/%.17Lg", t, q.min_dihedral,
                  o.min_dih, q.max_dihedral, o.max_dih, q.volume, o.volume,
                  q.rho, o.rho);
    }
    CHECK(bad == 0, "%d random tets disagree with the oracle", bad);
}

/* Badly shaped tets: angles from the projection formula, which does not
 * share any step with the face-normal method. */
static void test_bad_shapes(void)
{
    /* cap: d just above the centroid of abc, max dihedral near 180 */
    double a[3] = { 0, 0, 0 }, b[3] = { 1, 0, 0 }, c[3] = { 0.5, 0.8, 0 };
    double cap[3] = { 0.5, 0.8 / 3.0, 1e-3 };
    check_against_oracle("cap", a, b, c, cap, 1e-9);
    dl_tetq q;
    dl_tet_quality(a, b, c, cap, &q);
    CHECK(q.max_dihedral > 179.0, "cap max dihedral %.17g", q.max_dihedral);
    /* needle: one vertex far away */
    double far[3] = { 0.3, 0.2, 1e4 };
    check_against_oracle("needle", a, b, c, far, 1e-9);
    /* wedge: a very short edge */
    double a2[3] = { 1e-7, 0, 0 };
    double top[3] = { 0.4, 0.3, 0.7 };
    check_against_oracle("wedge", a, a2, c, top, 1e-9);
    /* slivers: a square with alternate heights, thinner and thinner */
    for (int k = 1; k <= 12; k += 1) {
        double h = pow(10.0, -k);
        double s0[3] = { 0, 0, h }, s1[3] = { 1, 0, -h }, s2[3] = { 1, 1, h };
        double s3[3] = { 0, 1, -h };
        char what[32];
        snprintf(what, sizeof what, "sliver h=1e-%d", k);
        check_against_oracle(what, s0, s1, s2, s3, 1e-12);
        dl_tetq sq;
        dl_tet_quality(s0, s1, s2, s3, &sq);
        CHECK(sq.min_dihedral > 0.0 && sq.max_dihedral < 180.0
              && isfinite(sq.rho), "%s: min %.17g max %.17g rho %.17g",
              what, sq.min_dihedral, sq.max_dihedral, sq.rho);
    }
    /* nearly flat in a tilted plane (f + s u + t v, u = (1,1,1),
     * v = (0,1,-1/2)), the last point lifted along the normal u x v: the
     * determinant is tiny against the products of coordinates, so this is
     * where a flatness test that is too coarse would show */
    double f[3] = { 0.125, 0.75, 0.25 }, g[3] = { 1.125, 1.75, 1.25 };
    double h[3] = { 0.125, 1.75, -0.25 };
    for (int k = 4; k <= 12; k += 2) {
        double dlt = pow(10.0, -k);
        double lift[3] = { 0.625 - 1.5 * dlt, 1.5 + 0.5 * dlt, 0.625 + dlt };
        char what[40];
        snprintf(what, sizeof what, "tilted near-flat 1e-%d", k);
        check_against_oracle(what, f, g, h, lift, 1e-12);
        dl_tetq tq;
        dl_tet_quality(f, g, h, lift, &tq);
        CHECK(tq.min_dihedral > 0.0 && isfinite(tq.rho), "%s: min %.17g",
              what, tq.min_dihedral);
    }
}

static void check_flat(const char *what, const double *a, const double *b,
                       const double *c, const double *d)
{
    dl_tetq q;
    dl_tet_quality(a, b, c, d, &q);
    CHECK(q.min_dihedral == 0.0 && q.max_dihedral == 180.0
          && q.sigma == 0.0 && q.sigma_norm == 0.0 && q.volume == 0.0
          && isinf(q.rho) && q.rho > 0,
          "%s: min %.17g max %.17g sigma %.17g vol %.17g rho %.17g", what,
          q.min_dihedral, q.max_dihedral, q.sigma, q.volume, q.rho);
    CHECK(dl_tet_min_dihedral(a, b, c, d) == 0.0, "%s: min dihedral %.17g",
          what, dl_tet_min_dihedral(a, b, c, d));
}

static void test_flat(void)
{
    double a[3] = { 0, 0, 0 }, b[3] = { 1, 0, 0 }, c[3] = { 0, 1, 0 };
    double d[3] = { 0.3, 0.4, 0 }, e[3] = { 2, 0, 0 };
    check_flat("coplanar", a, b, c, d);
    check_flat("coplanar outside", a, b, c, e);
    check_flat("collinear", a, b, e, e);
    check_flat("coincident pair", a, b, c, c);
    check_flat("all equal", a, a, a, a);
    /* a tilted plane: f + s u + t v with u = (1,1,1), v = (0,1,-1/2); every
     * coordinate is a dyadic rational, so the points are exactly coplanar */
    double f[3] = { 0.125, 0.75, 0.25 }, g[3] = { 1.125, 1.75, 1.25 };
    double h[3] = { 0.125, 1.75, -0.25 }, k[3] = { 0.625, 1.5, 0.625 };
    check_flat("coplanar tilted", f, g, h, k);
    check_flat("coplanar tilted, reordered", h, f, k, g);
}

static int parity(const int *p)
{
    int s = 0;
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++)
            s += p[i] > p[j];
    return s & 1;
}

static void test_permutations(void)
{
    double p[4][3] = { { 0.1, 0.2, 0.05 }, { 1.3, 0.1, -0.2 },
                       { 0.4, 0.9, 0.3 }, { 0.6, 0.5, 0.12 } };
    dl_tetq ref;
    dl_tet_quality(p[0], p[1], p[2], p[3], &ref);
    int perm[4], n = 0;
    for (perm[0] = 0; perm[0] < 4; perm[0]++)
        for (perm[1] = 0; perm[1] < 4; perm[1]++)
            for (perm[2] = 0; perm[2] < 4; perm[2]++) {
                perm[3] = 6 - perm[0] - perm[1] - perm[2];
                if (perm[0] == perm[1] || perm[0] == perm[2]
                    || perm[1] == perm[2])
                    continue;
                dl_tetq q;
                dl_tet_quality(p[perm[0]], p[perm[1]], p[perm[2]],
                               p[perm[3]], &q);
                double sgn = parity(perm) ? -1.0 : 1.0;
                CHECK(fabs(q.min_dihedral - ref.min_dihedral) < 1e-12
                      && fabs(q.max_dihedral - ref.max_dihedral) < 1e-12
                      && fabs(q.volume - sgn * ref.volume) < 1e-15
                      && fabs(q.sigma - sgn * ref.sigma) < 1e-14
                      && fabs(q.rho - ref.rho) < 1e-12,
                      "permutation %d%d%d%d: min %.17g max %.17g vol %.17g",
                      perm[0], perm[1], perm[2], perm[3], q.min_dihedral,
                      q.max_dihedral, q.volume);
                n++;
            }
    CHECK(n == 24, "%d permutations", n);
}

static void test_scale_translate(void)
{
    double p[4][3] = { { 0.1, 0.2, 0.05 }, { 1.3, 0.1, -0.2 },
                       { 0.4, 0.9, 0.3 }, { 0.6, 0.5, 0.12 } };
    dl_tetq ref;
    dl_tet_quality(p[0], p[1], p[2], p[3], &ref);
    const double scales[] = { 1e-150, 1e-300, 3.7, 1e25, 1e29 };
    for (int s = 0; s < 5; s++) {
        double q[4][3];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 3; j++)
                q[i][j] = p[i][j] * scales[s];
        dl_tetq t;
        dl_tet_quality(q[0], q[1], q[2], q[3], &t);
        double v3 = scales[s] * scales[s] * scales[s];
        CHECK(fabs(t.min_dihedral - ref.min_dihedral) < 1e-10
              && fabs(t.max_dihedral - ref.max_dihedral) < 1e-10
              && fabs(t.sigma - ref.sigma) < 1e-12 * fabs(ref.sigma)
              && fabs(t.rho - ref.rho) < 1e-12 * ref.rho
              && (v3 == 0 || isinf(v3)
                  || fabs(t.volume / v3 - ref.volume)
                     < 1e-9 * fabs(ref.volume)),
              "scale %g: min %.17g max %.17g sigma %.17g rho %.17g", scales[s],
              t.min_dihedral, t.max_dihedral, t.sigma, t.rho);
    }
    double shift[3] = { 1e3, -2e3, 5e2 };
    double q[4][3];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++)
            q[i][j] = p[i][j] + shift[j];
    dl_tetq t;
    dl_tet_quality(q[0], q[1], q[2], q[3], &t);
    CHECK(fabs(t.min_dihedral - ref.min_dihedral) < 1e-8
          && fabs(t.max_dihedral - ref.max_dihedral) < 1e-8
          && fabs(t.rho - ref.rho) < 1e-9 * ref.rho
          && fabs(t.volume - ref.volume) < 1e-9 * fabs(ref.volume),
          "translated: min %.17g max %.17g rho %.17g vol %.17g",
          t.min_dihedral, t.max_dihedral, t.rho, t.volume);
}

static double sin2_deg(double deg)
{
    double s = sin(deg * 3.14159265358979323846 / 180.0);
    return s * s;
}

/* dl_tet_min_dihedral in all 24 vertex orders: the smallest and the
 * largest value it rounds to. */
static void min_dihedral_orders(const double p[4][3], double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++)
            for (int c = 0; c < 4; c++) {
                int d = 6 - a - b - c;
                if (a == b || a == c || b == c)
                    continue;
                double m = dl_tet_min_dihedral(p[a], p[b], p[c], p[d]);
                *lo = fmin(*lo, m);
                *hi = fmax(*hi, m);
            }
}

/* One tet against bars around its own angles: the filter may say 1 only
 * when every order of the measure is above the bar (sound), and must say 1
 * when the oracle's angles clear the bar by a degree and the tet's span is
 * one it takes (it decides). Returns the number of bars it decided. */
static int check_clear(const char *what, const double p[4][3], int *bad)
{
    oracle o;
    compute_oracle(p[0], p[1], p[2], p[3], &o);
    double lo, hi, span = 0;
    min_dihedral_orders(p, &lo, &hi);
    for (int i = 1; i < 4; i++)
        for (int j = 0; j < 3; j++)
            span = fmax(span, fabs(p[i][j] - p[0][j]));
    double m = (double)o.min_dih, bars[8] = { lo, hi, nextafter(lo, 0),
        m - 1e-7, m + 1e-7, m - 1.5, 0.5 + 60 * urand(), m * urand() };
    int decided = 0;
    for (int k = 0; k < 8; k++) {
        double bar = bars[k];
        int said = dl_tet_dihedrals_clear(p[0], p[1], p[2], p[3],
                                          sin2_deg(bar));
        decided += said;
        int must = bar >= 0.5 && bar <= 60 && span > 0x1p-59 &&
                   span < 0x1p59 && o.min_dih > bar + 1 &&
                   o.max_dih < 179 - bar;
        if ((said && !(lo > bar)) || (must && !said)) {
            if ((*bad)++ < 5)
                CHECK(0, "%s: bar %.17g said %d, measure %.17g-%.17g, "
                      "oracle %.17Lg-%.17Lg", what, bar, said, lo, hi,
                      o.min_dih, o.max_dih);
        }
    }
    return decided;
}

/* The filter the repair runs before measuring a probe's new tet
 * (dl_tet_dihedrals_clear). */
static void test_clear_filter(void)
{
    int bad = 0, decided = 0;
    double p[4][3];
    for (int t = 0; t < 3000; t++) {
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 3; j++)
                p[i][j] = urand() * 2 - 1;
        decided += check_clear("random", p, &bad);
    }
    CHECK(decided > 3000, "the filter decided only %d of 24000 bars",
          decided);
    /* slivers, caps and near-flat tets, at tiny and huge scales */
    const double scales[] = { 1.0, 1e-3, 1e3, 1e-30, 1e30, 0x1p-61, 0x1p61 };
    for (int sc = 0; sc < 7; sc++)
        for (int k = 0; k <= 14; k++) {
            double h = pow(10.0, -k), f = scales[sc];
            double sl[4][3] = { { 0, 0, h }, { 1, 0, -h }, { 1, 1, h },
                                { 0, 1, -h } };
            double cap[4][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0.5, 0.8, 0 },
                                 { 0.5, 0.8 / 3.0, h } };
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < 3; j++) {
                    sl[i][j] *= f;
                    cap[i][j] *= f;
                }
            check_clear("sliver", sl, &bad);
            check_clear("cap", cap, &bad);
        }
    double reg[4][3] = { { 1, 1, 1 }, { 1, -1, -1 }, { -1, 1, -1 },
                         { -1, -1, 1 } };
    CHECK(dl_tet_dihedrals_clear(reg[0], reg[1], reg[2], reg[3],
                                 sin2_deg(60)),
          "regular tet (70.5 degrees) not clear of 60");
    CHECK(!dl_tet_dihedrals_clear(reg[0], reg[1], reg[2], reg[3],
                                  sin2_deg(65)),
          "a bar of 65 degrees is past the filter's range");
    CHECK(!dl_tet_dihedrals_clear(reg[0], reg[1], reg[2], reg[3],
                                  sin2_deg(0.2)),
          "a bar of 0.2 degrees is below the filter's range");
    CHECK(bad == 0, "%d filter answers wrong", bad);
}

static dl_tetq synth(double mind, double sn, double rho)
{
    dl_tetq t;
    memset(&t, 0, sizeof t);
    t.min_dihedral = mind;
    t.max_dihedral = 100.0;
    t.sigma_norm = sn;
    t.sigma = sn * DL_SIGMA_REGULAR;
    t.rho = rho;
    t.volume = 1.0;
    return t;
}

static int64_t hist_sum(const int64_t *h, int n)
{
    int64_t s = 0;
    for (int i = 0; i < n; i++)
        s += h[i];
    return s;
}

/* Bin edges: exactly on an edge goes up, the top edge and beyond go in the
 * last bin, negatives and NaN in the first. */
static void test_bins(void)
{
    struct { double mind, sn, rho; int bd, bs, br; } c[] = {
        { 0.0, 0.0, 0.0, 0, 0, 0 },
        { 5.0, 0.1, 0.1, 5, 1, 1 },
        { 4.999999, 0.0999999, 0.0999999, 4, 0, 0 },
        { 89.999, 4.999, 4.999, 89, 49, 49 },
        { 90.0, 5.0, 5.0, 89, 49, 49 },
        { 120.0, 7.5, INFINITY, 89, 49, 49 },
        { -1.0, -0.3, -2.0, 0, 0, 0 },
        { 45.5, 2.5, 2.5, 45, 25, 25 },
        { NAN, NAN, NAN, 0, 0, 0 },
    };
    int nc = (int)(sizeof c / sizeof c[0]);
    for (int i = 0; i < nc; i++) {
        dl_quality q;
        dl_quality_init(&q);
        dl_tetq t = synth(c[i].mind, c[i].sn, c[i].rho);
        dl_quality_add(&q, &t);
        dl_quality_finish(&q);
        CHECK(q.hist_dihedral[c[i].bd] == 1, "case %d: min dihedral %g not "
              "in bin %d", i, c[i].mind, c[i].bd);
        CHECK(q.hist_sigma[c[i].bs] == 1, "case %d: sigma_norm %g not in bin "
              "%d", i, c[i].sn, c[i].bs);
        CHECK(q.hist_rho[c[i].br] == 1, "case %d: rho %g not in bin %d", i,
              c[i].rho, c[i].br);
        CHECK(hist_sum(q.hist_dihedral, DL_HIST_DIHEDRAL) == 1
              && hist_sum(q.hist_sigma, DL_HIST_SIGMA) == 1
              && hist_sum(q.hist_rho, DL_HIST_RHO) == 1, "case %d: counts", i);
    }
    /* thresholds are strict: 5.0 is not below 5 */
    dl_quality q;
    dl_quality_init(&q);
    double v[] = { 4.9, 5.0, 9.99, 10.0, 14.0, 19.9, 20.0, 30.0 };
    for (int i = 0; i < 8; i++) {
        dl_tetq t = synth(v[i], 0.5, 1.0);
        dl_quality_add(&q, &t);
    }
    dl_quality_finish(&q);
    CHECK(q.below[0] == 1 && q.below[1] == 3 && q.below[2] == 5
          && q.below[3] == 6, "below %lld %lld %lld %lld",
          (long long)q.below[0], (long long)q.below[1], (long long)q.below[2],
          (long long)q.below[3]);
    const double want[4] = { 5.0, 10.0, 15.0, 20.0 };
    for (int i = 0; i < DL_N_THRESHOLDS; i++)
        CHECK(dl_quality_threshold(i) == want[i], "threshold %d = %g", i,
              dl_quality_threshold(i));
    CHECK(dl_quality_threshold(-1) == 0.0 && dl_quality_threshold(4) == 0.0,
          "out-of-range thresholds");
}

static void test_accumulate(void)
{
    dl_quality q;
    dl_quality_init(&q);
    dl_quality_finish(&q);
    CHECK(q.n_tets == 0 && q.min_dihedral.min == 0 && q.min_dihedral.max == 0
          && q.min_dihedral.mean == 0 && q.rho.mean == 0 && q.below[0] == 0,
          "empty accumulator not zero");

    enum { N = 5000 };
    static dl_tetq t[N];
    dl_quality_init(&q);
    double mn = 1e300, mx = -1e300, sum = 0, rmax = 0;
    int64_t below[4] = { 0, 0, 0, 0 }, bin12 = 0;
    for (int i = 0; i < N; i++) {
        double p[4][3];
        for (int k = 0; k < 4; k++)
            for (int j = 0; j < 3; j++)
                p[k][j] = urand();
        dl_tet_quality(p[0], p[1], p[2], p[3], &t[i]);
        dl_quality_add(&q, &t[i]);
        double m = t[i].min_dihedral;
        mn = m < mn ? m : mn;
        mx = m > mx ? m : mx;
        sum += m;
        rmax = t[i].rho > rmax ? t[i].rho : rmax;
        for (int k = 0; k < 4; k++)
            below[k] += m < 5.0 * (k + 1);
        bin12 += m >= 12.0 && m < 13.0;
    }
    dl_quality_finish(&q);
    CHECK(q.n_tets == N, "n_tets %lld", (long long)q.n_tets);
    CHECK(hist_sum(q.hist_dihedral, DL_HIST_DIHEDRAL) == N
          && hist_sum(q.hist_sigma, DL_HIST_SIGMA) == N
          && hist_sum(q.hist_rho, DL_HIST_RHO) == N, "histograms do not sum "
          "to n_tets");
    CHECK(q.min_dihedral.min == mn && q.min_dihedral.max == mx,
          "min dihedral range %.17g..%.17g, want %.17g..%.17g",
          q.min_dihedral.min, q.min_dihedral.max, mn, mx);
    CHECK(fabs(q.min_dihedral.mean - sum / N) <= 1e-12 * (sum / N),
          "mean %.17g, want %.17g", q.min_dihedral.mean, sum / N);
    CHECK(q.rho.max == rmax, "rho max %.17g, want %.17g", q.rho.max, rmax);
    for (int k = 0; k < 4; k++)
        CHECK(q.below[k] == below[k], "below[%d] = %lld, want %lld", k,
              (long long)q.below[k], (long long)below[k]);
    CHECK(q.hist_dihedral[12] == bin12, "bin 12 holds %lld, want %lld",
          (long long)q.hist_dihedral[12], (long long)bin12);
    /* a flat tet: finite stats except rho, counted in the overflow bin */
    double a[3] = { 0, 0, 0 }, b[3] = { 1, 0, 0 }, c[3] = { 0, 1, 0 };
    dl_tetq f;
    dl_tet_quality(a, b, c, c, &f);
    dl_quality_add(&q, &f);
    dl_quality_finish(&q);
    CHECK(q.hist_rho[DL_HIST_RHO - 1] >= 1 && q.hist_dihedral[0] >= 1
          && q.min_dihedral.min == 0.0 && isinf(q.rho.max)
          && !isnan(q.min_dihedral.mean), "flat tet in the accumulator");
}

int main(void)
{
    test_regular();
    test_corner();
    test_random_vs_oracle();
    test_bad_shapes();
    test_flat();
    test_permutations();
    test_scale_translate();
    test_clear_filter();
    test_bins();
    test_accumulate();
    TEST_REPORT("test_quality");
}
