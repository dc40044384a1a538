/* test_predicates.c: core/predicates.c against exact rational arithmetic
 * (GMP mpq; mpq_set_d is exact). The oracles are written from geometry, not
 * from the implementation's formulas: orient3d as a triple product, in-sphere
 * and in-circle as "is the lifted point below the affine interpolation of the
 * lifted vertices" with barycentric coordinates, the symbolic perturbation as
 * actual tiny rational perturbations 2^-200k of the lifted coordinates.
 * Each category is one CHECK that reports its first wrong case. Ends with a
 * small ns/call benchmark (printed, not asserted). */
#include <gmp.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "predicates.h"
#include "predicates_internal.h"
#include "testhelp.h"

/* ---- random numbers (splitmix64, deterministic seed) */

static uint64_t rng_state = 0x5eed2024cafef00dULL;

static uint64_t rnd(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double urand(void) { return (double)(rnd() >> 11) * 0x1p-53; }
static int irand(int n) { return (int)(rnd() % (uint64_t)n); }
static double srand1(void) { return 2.0 * urand() - 1.0; }

/* Brings a generated coordinate into the contract of predicates.h. */
static double fixc(double x)
{
    if (fabs(x) < DL_COORD_MIN)
        return 0.0;
    if (fabs(x) > DL_COORD_MAX)
        return x > 0 ? DL_COORD_MAX : -DL_COORD_MAX;
    return x;
}

static double ulps(double x, int k)
{
    for (; k > 0; k--)
        x = nextafter(x, INFINITY);
    for (; k < 0; k++)
        x = nextafter(x, -INFINITY);
    return fixc(x);
}

/* ---- tallies: one CHECK per category */

typedef struct {
    const char *name;
    long n, bad;
    char first[768];
} tally;

static void tally_init(tally *t, const char *name)
{
    t->name = name;
    t->n = t->bad = 0;
    t->first[0] = '\0';
}

static void tally_case(tally *t, int ok, const double *const *p, int np,
                       const char *fmt, ...)
{
    t->n++;
    if (ok)
        return;
    if (t->bad++ > 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    int len = vsnprintf(t->first, sizeof t->first, fmt, ap);
    va_end(ap);
    for (int i = 0; i < np && len > 0 && len < (int)sizeof t->first; i++)
        len += snprintf(t->first + len, sizeof t->first - (size_t)len,
                        " (%.17g, %.17g, %.17g)", p[i][0], p[i][1], p[i][2]);
}

static void tally_end(tally *t)
{
    CHECK(t->bad == 0, "%s: %ld of %ld cases wrong; first: %s", t->name,
          t->bad, t->n, t->first);
    printf("  %-44s %7ld cases, %ld wrong\n", t->name, t->n, t->bad);
}

/* ---- GMP oracles */

static mpq_t qs[24]; /* scratch of the oracles below, never nested */
static mpq_t qv[12]; /* values held across q_cross/q_orient calls */

static void q_sub_d(mpq_t r, double x, double y)
{
    mpq_set_d(r, x);
    mpq_set_d(qs[23], y);
    mpq_sub(r, r, qs[23]);
}

/* n = (y - x) x (z - x) */
static void q_cross(mpq_t n[3], const double *x, const double *y,
                    const double *z)
{
    mpq_t *u = qs, *v = qs + 3, *t = qs + 6;
    for (int k = 0; k < 3; k++) {
        q_sub_d(u[k], y[k], x[k]);
        q_sub_d(v[k], z[k], x[k]);
    }
    for (int k = 0; k < 3; k++) {
        int i = (k + 1) % 3, j = (k + 2) % 3;
        mpq_mul(t[0], u[i], v[j]);
        mpq_mul(t[1], u[j], v[i]);
        mpq_sub(n[k], t[0], t[1]);
    }
}

/* r = n . (w - x) */
static void q_dot_from(mpq_t r, mpq_t n[3], const double *w, const double *x)
{
    mpq_set_ui(r, 0, 1);
    for (int k = 0; k < 3; k++) {
        q_sub_d(qs[9], w[k], x[k]);
        mpq_mul(qs[9], qs[9], n[k]);
        mpq_add(r, r, qs[9]);
    }
}

/* r = det[b-a; c-a; d-a] = ((b-a) x (c-a)) . (d-a) */
static void q_orient(mpq_t r, const double *a, const double *b,
                     const double *c, const double *d)
{
    mpq_t *n = qs + 12;
    q_cross(n, a, b, c);
    q_dot_from(r, n, d, a);
}

static int q_orient_sign(const double *a, const double *b, const double *c,
                         const double *d)
{
    q_orient(qv[0], a, b, c, d);
    return mpq_sgn(qv[0]);
}

/* r = |p|^2 */
static void q_lift(mpq_t r, const double *p)
{
    mpq_set_ui(r, 0, 1);
    for (int k = 0; k < 3; k++) {
        mpq_set_d(qs[20], p[k]);
        mpq_mul(qs[20], qs[20], qs[20]);
        mpq_add(r, r, qs[20]);
    }
}

static int lex_oracle(const double *a, const double *b)
{
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k])
            return a[k] < b[k] ? -1 : 1;
    return 0;
}

/* r += 2^(-200 g) where g = 1 + number of points lexicographically greater
 * than p[i]: the greatest point gets the largest perturbation. */
static void q_add_perturbation(mpq_t r, const double *const *p, int np,
                               int i)
{
    int g = 1;
    for (int j = 0; j < np; j++)
        g += lex_oracle(p[j], p[i]) > 0;
    mpq_set_ui(qs[21], 1, 1);
    mpq_div_2exp(qs[21], qs[21], 200UL * (unsigned long)g);
    mpq_add(r, r, qs[21]);
}

/* In-sphere by lifting: e is inside iff the lifted e lies below the affine
 * function interpolating the lifted a..d, i.e. sum_i lambda_i(e) w_i > w_e
 * with lambda_i the barycentric coordinates (volume ratios). perturb adds
 * the symbolic perturbation to each w. Needs orient(abcd) != 0. */
static int q_insphere(const double *const p[5], int perturb)
{
    mpq_t *o = qv + 1, *w = qv + 2, *val = qv + 3, *oi = qv + 4;
    q_orient(*o, p[0], p[1], p[2], p[3]);
    mpq_set_ui(*val, 0, 1);
    for (int i = 0; i < 5; i++) {
        q_lift(*w, p[i]);
        if (perturb)
            q_add_perturbation(*w, p, 5, i);
        if (i < 4) {
            const double *q[4] = {p[0], p[1], p[2], p[3]};
            q[i] = p[4];
            q_orient(*oi, q[0], q[1], q[2], q[3]);
        } else {
            mpq_neg(*oi, *o);
        }
        mpq_mul(*w, *w, *oi);
        mpq_add(*val, *val, *w);
    }
    return mpq_sgn(*val) * mpq_sgn(*o);
}

/* In-circle of coplanar points by the same lifting within the plane; the
 * barycentric coordinates are signed areas measured along N. */
static int q_incircle(const double *const p[4], int perturb)
{
    mpq_t *n = qv + 1, *m = qv + 4, *val = qv + 7, *w = qv + 8,
          *ar = qv + 9;
    q_cross(n, p[0], p[1], p[2]);
    mpq_set_ui(*val, 0, 1);
    for (int i = 0; i < 4; i++) {
        q_lift(*w, p[i]);
        if (perturb)
            q_add_perturbation(*w, p, 4, i);
        if (i < 3) {
            const double *q[3] = {p[0], p[1], p[2]};
            q[i] = p[3];
            q_cross(m, q[0], q[1], q[2]);
        } else {
            for (int k = 0; k < 3; k++)
                mpq_neg(m[k], n[k]);
        }
        mpq_set_ui(*ar, 0, 1);
        for (int k = 0; k < 3; k++) {
            mpq_mul(qs[22], m[k], n[k]);
            mpq_add(*ar, *ar, qs[22]);
        }
        mpq_mul(*w, *w, *ar);
        mpq_add(*val, *val, *w);
    }
    return mpq_sgn(*val);
}

/* CGAL's projection order: xy (N_z), yz (N_x), xz (-N_y). */
static int q_orient_coplanar(const double *p, const double *q,
                             const double *r)
{
    mpq_t *n = qv + 1;
    q_cross(n, p, q, r);
    if (mpq_sgn(n[2]) != 0)
        return mpq_sgn(n[2]);
    if (mpq_sgn(n[0]) != 0)
        return mpq_sgn(n[0]);
    return -mpq_sgn(n[1]);
}

/* sign(((q-p) x (r-p)) . nrm) for an integer normal */
static int q_side_normal(const double *p, const double *q, const double *r,
                         const double *nrm)
{
    mpq_t *n = qv + 1;
    double zero[3] = {0, 0, 0};
    q_cross(n, p, q, r);
    q_dot_from(qv[4], n, nrm, zero);
    return mpq_sgn(qv[4]);
}

/* ---- generators */

static void gen_uniform(double *p, double s)
{
    for (int k = 0; k < 3; k++)
        p[k] = fixc(s * srand1());
}

static double mixed_mag(void)
{
    double e = -30.0 + 60.0 * urand();
    return fixc((irand(2) ? 1 : -1) * (1.0 + urand()) * pow(10.0, e));
}

/* d near the plane of a, b, c, then moved by a few ulps. */
static void gen_near_plane(double p[4][3], int mixed)
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            p[i][k] = mixed ? mixed_mag() : srand1();
    double s = 3 * urand() - 1, t = 3 * urand() - 1;
    for (int k = 0; k < 3; k++) {
        double v = p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
        p[3][k] = ulps(fixc(v), irand(7) - 3);
    }
}

static void gen_sphere_point(double *p, const double *c, double r)
{
    double u[3], n2;
    do {
        for (int k = 0; k < 3; k++)
            u[k] = srand1();
        n2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    } while (n2 < 0.01 || n2 > 1);
    double n = sqrt(n2);
    for (int k = 0; k < 3; k++)
        p[k] = fixc(c[k] + r * u[k] / n);
}

static void gen_near_sphere(double p[5][3])
{
    double c[3], r = 0.05 + urand();
    gen_uniform(c, 1.0);
    for (int i = 0; i < 5; i++)
        gen_sphere_point(p[i], c, r);
    int k = irand(3);
    p[4][k] = ulps(p[4][k], irand(5) - 2);
}

/* integer grid 0..n-1 plus an offset that is often 0, else a few ulps of 1
 * or a tiny constant */
static void gen_grid(double *p, int n)
{
    static const double off[] = {0, 0, 0, 0x1p-52, -0x1p-52, 0x1p-50,
                                 -0x1p-49, 1e-15, -3e-16, 0x1p-40};
    for (int k = 0; k < 3; k++)
        p[k] = (double)irand(n) + (irand(4) == 0 ? off[irand(10)] : 0.0);
}

static void scale_pts(double (*p)[3], int np, double s)
{
    for (int i = 0; i < np; i++)
        for (int k = 0; k < 3; k++)
            p[i][k] = fixc(p[i][k] * s);
}

/* ---- integer sphere and circle point sets */

#define SET_MAX 64
#define NSETS_MAX 256

typedef struct {
    int n;
    int v[SET_MAX][3];
} ptset;

static ptset spheres[NSETS_MAX], circles[NSETS_MAX];
static int n_spheres, n_circles;

/* All integer points with |x - c|^2 = r2 (and nrm . x = k when nrm). */
static void enum_set(ptset *s, const int *c, int r2, const int *nrm, int k)
{
    s->n = 0;
    for (int x = -7; x <= 7; x++)
        for (int y = -7; y <= 7; y++)
            for (int z = -7; z <= 7; z++) {
                int d0 = x - c[0], d1 = y - c[1], d2 = z - c[2];
                if (d0 * d0 + d1 * d1 + d2 * d2 != r2)
                    continue;
                if (nrm && nrm[0] * x + nrm[1] * y + nrm[2] * z != k)
                    continue;
                if (s->n < SET_MAX) {
                    s->v[s->n][0] = x;
                    s->v[s->n][1] = y;
                    s->v[s->n][2] = z;
                    s->n++;
                }
            }
}

static void build_sets(void)
{
    static const int nrms[][3] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0},
                                  {1, 1, 1}, {1, -1, 0}, {1, 2, -1},
                                  {2, -1, 3}, {0, 1, 1}, {1, 1, 0}};
    int c0[3] = {0, 0, 0};
    for (int r2 = 2; r2 <= 30 && n_spheres < NSETS_MAX; r2++) {
        int c[3] = {irand(3) - 1, irand(3) - 1, irand(3) - 1};
        enum_set(&spheres[n_spheres], c, r2, NULL, 0);
        if (spheres[n_spheres].n >= 6)
            n_spheres++;
    }
    for (int ni = 0; ni < 9; ni++)
        for (int k = 0; k <= 2; k++)
            for (int r2 = 1; r2 <= 40 && n_circles < NSETS_MAX; r2++) {
                enum_set(&circles[n_circles], c0, r2, nrms[ni], k);
                if (circles[n_circles].n >= 4)
                    n_circles++;
            }
}

/* Picks m distinct members of s, maps x -> (x + t) * 2^e. */
static void pick_set(const ptset *s, int m, double (*p)[3], int e, int t)
{
    int idx[8];
    for (int i = 0; i < m; i++) {
        int dup;
        do {
            idx[i] = irand(s->n);
            dup = 0;
            for (int j = 0; j < i; j++)
                dup |= idx[j] == idx[i];
        } while (dup);
        for (int k = 0; k < 3; k++)
            p[i][k] = ldexp((double)(s->v[idx[i]][k] + t), e);
    }
}

static int rand_exp(void)
{
    static const int es[] = {0, 0, 0, -1, -3, 2, 20, -40, 60, -90, 70};
    return es[irand(11)];
}

static int distinct(double (*p)[3], int np)
{
    for (int i = 0; i < np; i++)
        for (int j = 0; j < i; j++)
            if (lex_oracle(p[i], p[j]) == 0)
                return 0;
    return 1;
}

/* ---- orient3d */

static void orient_case(tally *t, const double *const p[4], int internal)
{
    int q = q_orient_sign(p[0], p[1], p[2], p[3]);
    int s = dl_orient3d(p[0], p[1], p[2], p[3]);
    tally_case(t, s == q, p, 4, "dl_orient3d %d, oracle %d:", s, q);
    if (internal) {
        int e = dl_pred_orient3d_exact(p[0], p[1], p[2], p[3]);
        int r = dl_pred_orient3d_raw(p[0], p[1], p[2], p[3]);
        tally_case(t, e == q && r == q, p, 4,
                   "exact %d, raw %d, oracle %d:", e, r, q);
    }
}

static void test_orient3d(int scale)
{
    double p[4][3];
    const double *const pp[4] = {p[0], p[1], p[2], p[3]};
    tally t;

    tally_init(&t, "orient3d random (+exact, raw)");
    for (int n = 0; n < 3000 * scale; n++) {
        for (int i = 0; i < 4; i++)
            gen_uniform(p[i], 1.0);
        orient_case(&t, pp, 1);
    }
    tally_end(&t);

    tally_init(&t, "orient3d near plane (ulps)");
    for (int n = 0; n < 6000 * scale; n++) {
        gen_near_plane(p, 0);
        orient_case(&t, pp, n % 4 == 0);
    }
    tally_end(&t);

    tally_init(&t, "orient3d grid + tiny offsets");
    for (int n = 0; n < 5000 * scale; n++) {
        for (int i = 0; i < 4; i++)
            gen_grid(p[i], 3);
        orient_case(&t, pp, n % 4 == 0);
    }
    tally_end(&t);

    tally_init(&t, "orient3d near plane scaled 2^k / 10^k");
    for (int n = 0; n < 4000 * scale; n++) {
        gen_near_plane(p, 0);
        if (n & 1)
            scale_pts(p, 4, ldexp(1.0, irand(199) - 99));
        else
            scale_pts(p, 4, pow(10.0, 56 * urand() - 28));
        orient_case(&t, pp, n % 4 == 0);
    }
    tally_end(&t);

}

static void test_orient3d_hard(int scale)
{
    double p[4][3];
    const double *const pp[4] = {p[0], p[1], p[2], p[3]};
    tally t;

    tally_init(&t, "orient3d mixed magnitudes 1e-30..1e30");
    for (int n = 0; n < 4000 * scale; n++) {
        if (n & 1) {
            for (int i = 0; i < 4; i++)
                for (int k = 0; k < 3; k++)
                    p[i][k] = mixed_mag();
        } else {
            gen_near_plane(p, 1);
        }
        orient_case(&t, pp, 1);
    }
    tally_end(&t);

    tally_init(&t, "orient3d exactly coplanar lattice points");
    for (int n = 0; n < 3000 * scale; n++) {
        int u[3], v[3], b[3], e = rand_exp();
        for (int k = 0; k < 3; k++) {
            u[k] = irand(9) - 4;
            v[k] = irand(9) - 4;
            b[k] = irand(2001) - 1000;
        }
        for (int i = 0; i < 4; i++) {
            int s = irand(7) - 3, r = irand(7) - 3;
            for (int k = 0; k < 3; k++)
                p[i][k] = ldexp((double)(b[k] + s * u[k] + r * v[k]), e);
        }
        orient_case(&t, pp, n % 2 == 0);
        tally_case(&t, dl_orient3d(p[0], p[1], p[2], p[3]) == 0, pp, 4,
                   "coplanar but nonzero:");
    }
    tally_end(&t);
}

/* ---- insphere */

/* Makes abcd positively oriented (by the oracle); 0 if it is flat. */
static int orient_positive(double (*p)[3])
{
    int o = q_orient_sign(p[0], p[1], p[2], p[3]);
    if (o < 0) {
        double t[3];
        memcpy(t, p[0], sizeof t);
        memcpy(p[0], p[1], sizeof t);
        memcpy(p[1], t, sizeof t);
    }
    return o != 0;
}

static long sphere_tests, sphere_told; /* dl_sphere_side's decided share */

static void insphere_case(tally *t, double p[5][3], int internal)
{
    const double *const pp[5] = {p[0], p[1], p[2], p[3], p[4]};
    if (!orient_positive(p))
        return;
    int q = q_insphere(pp, 0);
    int s = dl_insphere(p[0], p[1], p[2], p[3], p[4]);
    tally_case(t, s == q, pp, 5, "dl_insphere %d, oracle %d:", s, q);
    int ss = dl_insphere_sos(p[0], p[1], p[2], p[3], p[4]);
    tally_case(t, q == 0 ? ss != 0 : ss == q, pp, 5,
               "dl_insphere_sos %d, oracle %d:", ss, q);
    /* the prepared sphere, from two of its vertices as the origin (the
     * rotation abc -> bca keeps the orientation): a sign it gives must be
     * the oracle's, and it must give one for most random tets */
    for (int r = 0; r < 2; r++) {
        dl_sphere sp;
        if (r == 0)
            dl_sphere_init(&sp, p[0], p[1], p[2], p[3]);
        else
            dl_sphere_init(&sp, p[1], p[2], p[0], p[3]);
        int f = dl_sphere_side(&sp, p[4]);
        tally_case(t, f == 0 || f == q, pp, 5,
                   "dl_sphere_side %d (origin %d), oracle %d:", f, r, q);
        sphere_tests++;
        sphere_told += f != 0;
    }
    if (internal) {
        int e = dl_pred_insphere_exact(p[0], p[1], p[2], p[3], p[4]);
        int r = dl_pred_insphere_raw(p[0], p[1], p[2], p[3], p[4]);
        tally_case(t, e == q && r == q, pp, 5,
                   "exact %d, raw %d, oracle %d:", e, r, q);
    }
}

static void test_insphere(int scale)
{
    double p[5][3];
    tally t;

    tally_init(&t, "insphere random (+exact, raw)");
    sphere_tests = sphere_told = 0;
    for (int n = 0; n < 1500 * scale; n++) {
        for (int i = 0; i < 5; i++)
            gen_uniform(p[i], 1.0);
        insphere_case(&t, p, 1);
    }
    tally_end(&t);
    /* a filter that never decides would pass the cases above */
    CHECK(sphere_told >= 0.99 * sphere_tests,
          "dl_sphere_side decided %ld of %ld random cases", sphere_told,
          sphere_tests);

    tally_init(&t, "insphere near sphere (rounded, ulps)");
    for (int n = 0; n < 4000 * scale; n++) {
        gen_near_sphere(p);
        insphere_case(&t, p, n % 4 == 0);
    }
    tally_end(&t);

    tally_init(&t, "insphere grid + tiny offsets");
    for (int n = 0; n < 4000 * scale; n++) {
        for (int i = 0; i < 5; i++)
            gen_grid(p[i], 3);
        insphere_case(&t, p, n % 4 == 0);
    }
    tally_end(&t);

    tally_init(&t, "insphere near sphere scaled 2^k / 10^k");
    for (int n = 0; n < 3000 * scale; n++) {
        gen_near_sphere(p);
        if (n & 1)
            scale_pts(p, 5, ldexp(1.0, irand(199) - 99));
        else
            scale_pts(p, 5, pow(10.0, 56 * urand() - 28));
        insphere_case(&t, p, n % 4 == 0);
    }
    tally_end(&t);

    tally_init(&t, "insphere mixed magnitudes (+exact, raw)");
    for (int n = 0; n < 1500 * scale; n++) {
        for (int i = 0; i < 5; i++)
            for (int k = 0; k < 3; k++)
                p[i][k] = mixed_mag();
        insphere_case(&t, p, 1);
    }
    tally_end(&t);

    tally_init(&t, "insphere exactly cospherical integer sets");
    for (int n = 0; n < 2000 * scale; n++) {
        const ptset *s = &spheres[irand(n_spheres)];
        int e = rand_exp();
        pick_set(s, 5, p, e, e > 60 ? 0 : irand(2001) - 1000);
        insphere_case(&t, p, n % 2 == 0);
        tally_case(&t, !orient_positive(p) ||
                   dl_insphere(p[0], p[1], p[2], p[3], p[4]) == 0,
                   NULL, 0, "cospherical but nonzero");
    }
    tally_end(&t);
}

/* ---- insphere_sos */

/* The 12 even permutations of 4 elements. */
static const int even4[12][4] = {
    {0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 0, 3, 2},
    {1, 2, 0, 3}, {1, 3, 2, 0}, {2, 0, 1, 3}, {2, 1, 3, 0},
    {2, 3, 0, 1}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 2, 1, 0}};

/* For the 5 points, every choice of e among them: sos against the
 * perturbed-lifting oracle, invariance under even permutations of abcd,
 * never 0. */
static void sos_five(tally *t, tally *tinv, double src[5][3])
{
    if (!distinct(src, 5))
        return;
    for (int ei = 0; ei < 5; ei++) {
        double p[5][3];
        for (int i = 0, j = 0; i < 5; i++)
            if (i != ei)
                memcpy(p[j++], src[i], sizeof p[0]);
        memcpy(p[4], src[ei], sizeof p[0]);
        if (!orient_positive(p))
            continue;
        const double *const pp[5] = {p[0], p[1], p[2], p[3], p[4]};
        int q = q_insphere(pp, 1);
        int s = dl_insphere_sos(p[0], p[1], p[2], p[3], p[4]);
        tally_case(t, s == q && s != 0, pp, 5,
                   "dl_insphere_sos %d, perturbed oracle %d:", s, q);
        int same = 1;
        for (int k = 1; k < 12; k++) {
            const int *g = even4[k];
            same &= dl_insphere_sos(p[g[0]], p[g[1]], p[g[2]], p[g[3]],
                                    p[4]) == s;
        }
        tally_case(tinv, same, pp, 5, "not invariant under even perms:");
    }
}

static void test_insphere_sos(int scale)
{
    double p[5][3];
    tally t, tinv, tg;
    tally_init(&t, "insphere_sos cospherical vs perturbed GMP");
    tally_init(&tinv, "insphere_sos even-permutation invariance");
    for (int n = 0; n < 600 * scale; n++) {
        const ptset *s = &spheres[irand(n_spheres)];
        int e = rand_exp();
        pick_set(s, 5, p, e, e > 60 ? 0 : irand(2001) - 1000);
        if (n % 3 == 0) { /* mirror: changes the lexicographic order */
            int ax = irand(3);
            for (int i = 0; i < 5; i++)
                p[i][ax] = -p[i][ax];
        }
        sos_five(&t, &tinv, p);
    }
    tally_end(&t);
    tally_end(&tinv);

    tally_init(&tg, "insphere_sos 3x3x3 grid vs perturbed GMP");
    tally_init(&tinv, "insphere_sos grid even-permutation invariance");
    for (int n = 0; n < 600 * scale; n++) {
        for (int i = 0; i < 5; i++) {
            int dup;
            do {
                for (int k = 0; k < 3; k++)
                    p[i][k] = irand(3);
                dup = 0;
                for (int j = 0; j < i; j++)
                    dup |= lex_oracle(p[i], p[j]) == 0;
            } while (dup);
        }
        sos_five(&tg, &tinv, p);
    }
    tally_end(&tg);
    tally_end(&tinv);
}

/* ---- orient_coplanar */

static void lattice_plane(int u[3], int v[3], int b[3], int kind)
{
    for (int k = 0; k < 3; k++) {
        u[k] = irand(7) - 3;
        v[k] = irand(7) - 3;
        b[k] = irand(41) - 20;
    }
    if (kind == 1) /* vertical plane x = const: uses yz */
        u[0] = v[0] = 0;
    else if (kind == 2) /* y = const: uses xz */
        u[1] = v[1] = 0;
    else if (kind == 3) /* contains the z direction: N_z = 0 */
        u[0] = u[1] = 0;
}

static void lattice_point(double *p, const int *u, const int *v,
                          const int *b, int e)
{
    int s = irand(11) - 5, r = irand(11) - 5;
    for (int k = 0; k < 3; k++)
        p[k] = ldexp((double)(b[k] + s * u[k] + r * v[k]), e);
}

static void test_orient_coplanar(int scale)
{
    double p[3][3];
    const double *const pp[3] = {p[0], p[1], p[2]};
    tally t, tc;
    tally_init(&t, "orient_coplanar random/collinear vs GMP");
    for (int n = 0; n < 3000 * scale; n++) {
        if (n % 3 == 0) {
            for (int i = 0; i < 3; i++)
                gen_uniform(p[i], 1.0);
        } else { /* collinear or nearly, often axis-parallel */
            gen_grid(p[0], 4);
            gen_grid(p[1], 4);
            int m = irand(5) - 2;
            for (int k = 0; k < 3; k++)
                p[2][k] = p[0][k] + m * (p[1][k] - p[0][k]);
            if (n % 3 == 2)
                p[2][irand(3)] = ulps(p[2][irand(3)], irand(3) - 1);
        }
        int q = q_orient_coplanar(p[0], p[1], p[2]);
        int s = dl_orient_coplanar(p[0], p[1], p[2]);
        tally_case(&t, s == q, pp, 3, "dl_orient_coplanar %d, oracle %d:",
                   s, q);
    }
    tally_end(&t);

    tally_init(&tc, "orient_coplanar coherent within a plane");
    for (int n = 0; n < 300 * scale; n++) {
        int u[3], v[3], b[3], e = rand_exp();
        lattice_plane(u, v, b, n % 4);
        double nrm[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
        if (nrm[0] == 0 && nrm[1] == 0 && nrm[2] == 0)
            continue;
        int ref = 0, ok = 1;
        for (int m = 0; m < 20; m++) {
            for (int i = 0; i < 3; i++)
                lattice_point(p[i], u, v, b, e);
            int side = q_side_normal(p[0], p[1], p[2], nrm);
            int s = dl_orient_coplanar(p[0], p[1], p[2]);
            if (side == 0) {
                ok &= s == 0;
                continue;
            }
            if (ref == 0)
                ref = s * side;
            ok &= s * side == ref && ref != 0;
        }
        tally_case(&tc, ok, pp, 3, "incoherent signs on one plane, last:");
    }
    tally_end(&tc);
}

/* ---- incircle_sos */

static const int perm3[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1},
                                {1, 0, 2}, {0, 2, 1}, {2, 1, 0}};

/* p[3] coplanar with the (non-collinear) p[0..2]. */
static void incircle_case(tally *t, tally *tinv, double p[4][3])
{
    const double *const pp[4] = {p[0], p[1], p[2], p[3]};
    if (!distinct(p, 4) || q_orient_coplanar(p[0], p[1], p[2]) == 0 ||
        q_orient_sign(p[0], p[1], p[2], p[3]) != 0)
        return;
    int q0 = q_incircle(pp, 0), q = q_incircle(pp, 1);
    int x = dl_pred_incircle_coplanar(p[0], p[1], p[2], p[3]);
    int s = dl_incircle_sos(p[0], p[1], p[2], p[3]);
    tally_case(t, x == q0 && s == q && s != 0, pp, 4,
               "incircle %d (oracle %d), sos %d (perturbed oracle %d):", x,
               q0, s, q);
    int same = 1;
    for (int k = 1; k < 6; k++) {
        const int *g = perm3[k];
        same &= dl_incircle_sos(p[g[0]], p[g[1]], p[g[2]], p[3]) == s;
    }
    tally_case(tinv, same, pp, 4, "not invariant under permutations:");
}

static void test_incircle_sos(int scale)
{
    double p[4][3];
    tally t, tinv;
    tally_init(&t, "incircle lattice planes vs (perturbed) GMP");
    tally_init(&tinv, "incircle_sos permutation invariance");
    for (int n = 0; n < 2000 * scale; n++) {
        int u[3], v[3], b[3], e = rand_exp();
        lattice_plane(u, v, b, n % 5);
        for (int i = 0; i < 4; i++)
            lattice_point(p[i], u, v, b, e);
        incircle_case(&t, &tinv, p);
    }
    for (int n = 0; n < 1000 * scale; n++) {
        /* z = x/2 + y/4 + c with dyadic x, y of mixed size: coplanar
         * points whose differences are not exact doubles (bits span
         * 2^18..2^-29, so z is exact) */
        double c = ldexp((double)(irand(2001) - 1000), -irand(20));
        for (int i = 0; i < 4; i++) {
            p[i][0] = ldexp((double)(irand(1 << 20) - (1 << 19)),
                            -irand(21));
            p[i][1] = ldexp((double)(irand(1 << 20) - (1 << 19)),
                            -irand(21));
            p[i][2] = p[i][0] / 2 + p[i][1] / 4 + c;
        }
        incircle_case(&t, &tinv, p);
    }
    tally_end(&t);
    tally_end(&tinv);

    tally_init(&t, "incircle_sos cocircular sets vs perturbed GMP");
    tally_init(&tinv, "incircle_sos cocircular permutation invariance");
    for (int n = 0; n < 3000 * scale; n++) {
        const ptset *s = &circles[irand(n_circles)];
        int e = rand_exp();
        pick_set(s, 4, p, e, e > 60 ? 0 : irand(2001) - 1000);
        if (n % 3 == 0) {
            int ax = irand(3);
            for (int i = 0; i < 4; i++)
                p[i][ax] = -p[i][ax];
        }
        const double *const pp[4] = {p[0], p[1], p[2], p[3]};
        tally_case(&t, dl_pred_incircle_coplanar(p[0], p[1], p[2], p[3]) == 0
                   && q_incircle(pp, 0) == 0, pp, 4, "cocircular not 0:");
        incircle_case(&t, &tinv, p);
    }
    tally_end(&t);
    tally_end(&tinv);
}

static void test_lex(void)
{
    tally t;
    tally_init(&t, "lex_cmp");
    for (int n = 0; n < 3000; n++) {
        double a[3], b[3];
        const double *const pp[2] = {a, b};
        for (int k = 0; k < 3; k++) {
            a[k] = irand(3);
            b[k] = irand(3);
        }
        int s = dl_lex_cmp(a, b);
        tally_case(&t, s == lex_oracle(a, b) && dl_lex_cmp(b, a) == -s, pp,
                   2, "dl_lex_cmp %d:", s);
    }
    tally_end(&t);
}

/* ---- benchmark (printed, not asserted) */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define BN 4096

static void bench(int reps)
{
    static double pts[BN][5][3];
    static double grid[BN][5][3];
    for (int i = 0; i < BN; i++) {
        for (int j = 0; j < 5; j++)
            gen_uniform(pts[i][j], 1.0);
        orient_positive(pts[i]);
        const ptset *s = &spheres[irand(n_spheres)];
        pick_set(s, 5, grid[i], 0, 0);
        orient_positive(grid[i]);
    }
    volatile int sink = 0;
    int acc = 0;
    double t0 = now();
    for (int r = 0; r < reps; r++)
        for (int i = 0; i < BN; i++)
            acc += dl_orient3d(pts[i][0], pts[i][1], pts[i][2], pts[i][3]);
    double t1 = now();
    for (int r = 0; r < reps; r++)
        for (int i = 0; i < BN; i++)
            acc += dl_insphere_sos(pts[i][0], pts[i][1], pts[i][2],
                                   pts[i][3], pts[i][4]);
    double t2 = now();
    int greps = reps / 16 > 0 ? reps / 16 : 1;
    for (int r = 0; r < greps; r++)
        for (int i = 0; i < BN; i++)
            acc += dl_insphere_sos(grid[i][0], grid[i][1], grid[i][2],
                                   grid[i][3], grid[i][4]);
    double t3 = now();
    sink = acc;
    (void)sink;
    double n = (double)reps * BN;
    printf("  bench: dl_orient3d %.1f ns/call, dl_insphere_sos %.1f ns/call"
           " (random points, filtered path)\n", 1e9 * (t1 - t0) / n,
           1e9 * (t2 - t1) / n);
    printf("  bench: dl_insphere_sos %.1f ns/call on cospherical integer "
           "points (exact + tie-break)\n",
           1e9 * (t3 - t2) / ((double)greps * BN));
}

int main(void)
{
    const char *seed = getenv("DL_TEST_SEED");
    if (seed != NULL)
        rng_state = strtoull(seed, NULL, 0);
    printf("test_predicates: seed 0x%llx\n", (unsigned long long)rng_state);
    for (int i = 0; i < 24; i++)
        mpq_init(qs[i]);
    for (int i = 0; i < 12; i++)
        mpq_init(qv[i]);
    build_sets();
    CHECK(n_spheres >= 10 && n_circles >= 20, "%d spheres, %d circles",
          n_spheres, n_circles);
    int scale = test_fast() ? 1 : 2;
    test_lex();
    test_orient3d(scale);
    test_orient3d_hard(scale);
    test_insphere(scale);
    test_insphere_sos(scale);
    test_orient_coplanar(scale);
    test_incircle_sos(scale);
    bench(test_fast() ? 100 : 1000);
    for (int i = 0; i < 24; i++)
        mpq_clear(qs[i]);
    for (int i = 0; i < 12; i++)
        mpq_clear(qv[i]);
    TEST_REPORT("test_predicates");
}
