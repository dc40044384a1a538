/* test_oracle.c: the oracles tested on their own, before they judge the
 * engine: exact predicates against integer arithmetic and against their
 * own GMP path, the TetGen bridge, and every checker both on TetGen's
 * output (must pass) and on deliberately broken meshes (must fail). Uses
 * nothing from core/ but the dl_mesh struct. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "testhelp.h"
#include "../oracle/check.h"
#include "../oracle/exact.h"
#include "../oracle/tetgen_bridge.h"

/* splitmix64: the test's own deterministic random numbers. */
static uint64_t rng_state = 12345;

static uint64_t rng_next(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double rng_unit(void)
{
    return (double)(rng_next() >> 11) * (1.0 / 9007199254740992.0);
}

static double *uniform_points(int32_t n)
{
    double *x = malloc((size_t)n * 3 * sizeof *x);
    for (int32_t i = 0; i < 3 * n && x != NULL; i++)
        x[i] = rng_unit();
    return x;
}

/* k^3 grid points jittered by amp cells, wrapped into [0,1) when
 * periodic. */
static double *jittered_points(int k, double amp, int periodic)
{
    double *x = malloc((size_t)k * k * k * 3 * sizeof *x);
    int32_t n = 0;
    for (int a = 0; a < k && x != NULL; a++)
        for (int b = 0; b < k; b++)
            for (int c = 0; c < k; c++) {
                int idx[3] = {a, b, c};
                for (int j = 0; j < 3; j++) {
                    double v = (idx[j] + 0.5 + amp * (2 * rng_unit() - 1))
                             / k;
                    if (periodic)
                        v -= floor(v);
                    x[3 * n + j] = v;
                }
                n++;
            }
    return x;
}

/* A bounded mesh view of TetGen's Delaunay of xyz (tets malloc'd). */
static int tetgen_mesh(const double *xyz, int32_t np, dl_mesh *m)
{
    memset(m, 0, sizeof *m);
    m->np = np;
    m->xyz = (double *)xyz;
    m->box[0] = m->box[1] = m->box[2] = 1.0;
    return tg_delaunay(xyz, np, &m->tet, &m->nt, NULL);
}

static int periodic_mesh(const double *xyz, int32_t np, const double *box,
                         dl_mesh *m)
{
    memset(m, 0, sizeof *m);
    m->np = np;
    m->xyz = (double *)xyz;
    m->periodic = 1;
    memcpy(m->box, box, sizeof m->box);
    return tg_periodic_delaunay(xyz, np, box, &m->tet, &m->offset, &m->nt);
}

static void free_view(dl_mesh *m)
{
    free(m->tet);
    free(m->offset);
    m->tet = NULL;
    m->offset = NULL;
}

/* ---- exact predicates ---- */

static void test_predicate_basics(void)
{
    double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0};
    double z[3] = {0, 0, 1}, in[3] = {0.25, 0.25, 0.25};
    double out[3] = {2, 2, 2}, on[3] = {1, 1, 1}, on2[3] = {1, 1, 0};
    double flat[3] = {0.3, 0.4, 0};
    CHECK(ox_orient3d(o, x, y, z) == 1, "unit tet must be positive");
    CHECK(ox_orient3d(x, o, y, z) == -1, "swapped unit tet negative");
    CHECK(ox_orient3d(o, x, y, flat) == 0, "coplanar must be 0");
    CHECK(ox_insphere(o, x, y, z, in) == 1, "centre-ish point inside");
    CHECK(ox_insphere(o, x, y, z, out) == -1, "far point outside");
    CHECK(ox_insphere(o, x, y, z, on) == 0, "(1,1,1) on the sphere");
    CHECK(ox_insphere(o, x, y, z, on2) == 0, "(1,1,0) on the sphere");
    CHECK(ox_insphere_gmp(o, x, y, z, in) == 1, "gmp: inside");
    CHECK(ox_orient3d_gmp(o, x, y, z) == 1, "gmp: positive");
}

/* Exact int64 determinants on small integer coordinates. */
static int sgn64(int64_t v)
{
    return (v > 0) - (v < 0);
}

static int64_t det3i(const int64_t *u, const int64_t *v, const int64_t *w)
{
    return u[0] * (v[1] * w[2] - v[2] * w[1])
         - u[1] * (v[0] * w[2] - v[2] * w[0])
         + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

static int orient_int(const int64_t (*p)[3])
{
    int64_t u[3], v[3], w[3];
    for (int j = 0; j < 3; j++) {
        u[j] = p[1][j] - p[0][j];
        v[j] = p[2][j] - p[0][j];
        w[j] = p[3][j] - p[0][j];
    }
    return sgn64(det3i(u, v, w));
}

/* Sphere test by Cramer on integers: e inside iff |e - c|^2 < R^2 with
 * c = a + N / (2D); scaled by (2D)^2 to stay integral (no division). */
static int insphere_int(const int64_t (*p)[3], const int64_t *e)
{
    int64_t r[3][3], cr[3][3], len[3], n[3], d2, q[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[i][j] = p[i + 1][j] - p[0][j];
    for (int i = 0; i < 3; i++) {
        const int64_t *v = r[(i + 1) % 3], *w = r[(i + 2) % 3];
        for (int j = 0; j < 3; j++)
            cr[i][j] = v[(j + 1) % 3] * w[(j + 2) % 3]
                     - v[(j + 2) % 3] * w[(j + 1) % 3];
        len[i] = r[i][0] * r[i][0] + r[i][1] * r[i][1] + r[i][2] * r[i][2];
    }
    d2 = 2 * det3i(r[0], r[1], r[2]);
    for (int j = 0; j < 3; j++) {
        n[j] = len[0] * cr[0][j] + len[1] * cr[1][j] + len[2] * cr[2][j];
        q[j] = (e[j] - p[0][j]) * d2 - n[j]; /* (e - c) * 2D */
    }
    /* R * 2D = |N| */
    __int128 lhs = 0, rhs = 0;
    for (int j = 0; j < 3; j++) {
        lhs += (__int128)q[j] * q[j];
        rhs += (__int128)n[j] * n[j];
    }
    return lhs < rhs ? 1 : lhs > rhs ? -1 : 0;
}

/* Integer points under an exact affine map x -> base + i * 2^sh, so the
 * expected sign stays that of the integer determinant (the filter meets
 * far-from-origin, tiny (underflowing) and huge (overflowing) inputs). */
static void int_to_double(const int64_t *ip, double base, int sh, double *dp)
{
    for (int j = 0; j < 3; j++)
        dp[j] = base + ldexp((double)ip[j], sh);
}

static void check_int_case(const int64_t (*ip)[3], double base, int sh,
                           int *bad_o, int *bad_s)
{
    double p[5][3];
    for (int i = 0; i < 5; i++)
        int_to_double(ip[i], base, sh, p[i]);
    int so = orient_int(ip);
    if (ox_orient3d(p[0], p[1], p[2], p[3]) != so
        || ox_orient3d_gmp(p[0], p[1], p[2], p[3]) != so)
        (*bad_o)++;
    if (so <= 0)
        return;
    int ss = insphere_int(ip, ip[4]);
    if (ox_insphere(p[0], p[1], p[2], p[3], p[4]) != ss
        || ox_insphere_gmp(p[0], p[1], p[2], p[3], p[4]) != ss)
        (*bad_s)++;
}

static void test_predicates_integer(void)
{
    static const struct { double base; int sh; } maps[] = {
        {0.0, 0}, {0.5, -40}, {0.0, -1000}, {0.0, 900}, {-3.0, -45}};
    int ndeg = 0;
    for (size_t mi = 0; mi < sizeof maps / sizeof maps[0]; mi++) {
        int bad_o = 0, bad_s = 0;
        for (int trial = 0; trial < 4000; trial++) {
            int64_t ip[5][3];
            for (int i = 0; i < 5; i++)
                for (int j = 0; j < 3; j++)
                    ip[i][j] = (int64_t)(rng_next() % 7) - 3;
            if (orient_int(ip) < 0) {
                for (int j = 0; j < 3; j++) {
                    int64_t t = ip[0][j];
                    ip[0][j] = ip[1][j];
                    ip[1][j] = t;
                }
            }
            if (mi == 0)
                ndeg += orient_int(ip) == 0 || insphere_int(ip, ip[4]) == 0;
            check_int_case(ip, maps[mi].base, maps[mi].sh, &bad_o, &bad_s);
        }
        CHECK(bad_o == 0, "map %zu: %d orient3d signs differ from int64",
              mi, bad_o);
        CHECK(bad_s == 0, "map %zu: %d insphere signs differ from int64",
              mi, bad_s);
    }
    CHECK(ndeg > 200, "only %d degenerate integer cases: test too weak",
          ndeg);
}

static void swap3(double *a, double *b)
{
    for (int j = 0; j < 3; j++) {
        double t = a[j];
        a[j] = b[j];
        b[j] = t;
    }
}

static void random_unit_vector(double *u)
{
    double n;
    do {
        for (int j = 0; j < 3; j++)
            u[j] = 2 * rng_unit() - 1;
        n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    } while (n < 0.1 || n > 1.0);
    for (int j = 0; j < 3; j++)
        u[j] /= n;
}

/* Points on (rounded to) a sphere and points near planes: the filter must
 * agree with GMP on every one. */
static void test_predicates_near_degenerate(void)
{
    int bad_o = 0, bad_s = 0, zeros = 0;
    for (int trial = 0; trial < 6000; trial++) {
        double c[3], r = 0.01 + rng_unit(), p[5][3], u[3];
        for (int j = 0; j < 3; j++)
            c[j] = rng_unit();
        for (int i = 0; i < 5; i++) {
            random_unit_vector(u);
            for (int j = 0; j < 3; j++)
                p[i][j] = c[j] + r * u[j];
        }
        /* d near the plane of abc */
        double s = rng_unit(), t = rng_unit(), d[3];
        for (int j = 0; j < 3; j++)
            d[j] = p[0][j] + s * (p[1][j] - p[0][j])
                 + t * (p[2][j] - p[0][j]);
        int o1 = ox_orient3d(p[0], p[1], p[2], d);
        bad_o += o1 != ox_orient3d_gmp(p[0], p[1], p[2], d);
        zeros += o1 == 0;
        if (ox_orient3d(p[0], p[1], p[2], p[3]) < 0)
            swap3(p[0], p[1]);
        if (ox_orient3d(p[0], p[1], p[2], p[3]) == 0)
            continue;
        bad_s += ox_insphere(p[0], p[1], p[2], p[3], p[4])
              != ox_insphere_gmp(p[0], p[1], p[2], p[3], p[4]);
    }
    CHECK(bad_o == 0, "%d near-coplanar orient3d filter errors", bad_o);
    CHECK(bad_s == 0, "%d near-cospherical insphere filter errors", bad_s);
    printf("near-degenerate: %d exactly coplanar of 6000\n", zeros);
}

/* The search ball must contain every point that ox_insphere puts inside,
 * for ordinary, flat-ish and nearly flat tets; probes sit within 1e-10 of
 * the sphere, both sides. */
static int probe_ball(double (*p)[3], int *n_inside)
{
    double c[3], r, u[3], e[3];
    int bad = 0;
    if (ox_orient3d(p[0], p[1], p[2], p[3]) < 0)
        swap3(p[0], p[1]);
    if (ox_search_ball(p[0], p[1], p[2], p[3], c, &r) != 0)
        return 0;
    for (int i = 0; i < 4; i++) {
        double d = 0;
        for (int j = 0; j < 3; j++)
            d += (p[i][j] - c[j]) * (p[i][j] - c[j]);
        bad += !(sqrt(d) <= r);
    }
    for (int k = 0; k < 50; k++) {
        double f = 1.0 + (2 * rng_unit() - 1) * 1e-10, d = 0;
        random_unit_vector(u);
        for (int j = 0; j < 3; j++) {
            e[j] = c[j] + f * r / (1 + 1e-9) * u[j];
            d += (e[j] - c[j]) * (e[j] - c[j]);
        }
        if (ox_insphere(p[0], p[1], p[2], p[3], e) > 0) {
            (*n_inside)++;
            bad += !(sqrt(d) < r);
        }
    }
    return bad;
}

static void test_search_ball(void)
{
    int bad = 0, inside = 0, flat_refused = 0;
    for (int trial = 0; trial < 3000; trial++) {
        double p[4][3], n[3], h = trial % 3 == 0 ? 0.3
                                   : trial % 3 == 1 ? 1e-7 : 1e-14;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                p[i][j] = rng_unit();
        random_unit_vector(n);
        double s = rng_unit(), t = rng_unit();
        for (int j = 0; j < 3; j++)
            p[3][j] = p[0][j] + s * (p[1][j] - p[0][j])
                    + t * (p[2][j] - p[0][j]) + h * n[j];
        bad += probe_ball(p, &inside);
    }
    double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0};
    double d[3] = {0.5, 0.5, 0}, ctr[3], r;
    flat_refused = ox_search_ball(a, b, c, d, ctr, &r) == -1;
    CHECK(bad == 0, "%d search-ball violations", bad);
    CHECK(inside > 1000, "only %d probes inside: test too weak", inside);
    CHECK(flat_refused, "an exactly flat tet must have no ball");
}

/* ---- TetGen and the checkers on its output ---- */

static void test_tetgen_bounded(void)
{
    char msg[CHK_MSG];
    static const int32_t sizes[] = {4, 5, 50, 2000};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        double *x = uniform_points(sizes[i]);
        dl_mesh m;
        int rc = tetgen_mesh(x, sizes[i], &m);
        CHECK(rc == 0 && m.nt > 0, "tetgen failed on %d points", sizes[i]);
        long bad = chk_delaunay(&m, CHK_HULL, msg);
        CHECK(bad == 0, "tetgen %d points: %ld violations: %s", sizes[i],
              bad, msg);
        free_view(&m);
        free(x);
    }
    double *x = jittered_points(10, 0.3, 0);
    dl_mesh m;
    double secs = -1;
    int32_t *t2, n2;
    CHECK(tetgen_mesh(x, 1000, &m) == 0, "tetgen jittered");
    CHECK(chk_delaunay(&m, CHK_HULL, msg) == 0, "jittered: %s", msg);
    CHECK(tg_delaunay(x, 1000, &t2, &n2, &secs) == 0 && secs >= 0.0
          && secs < 60.0, "tetgen timing %g", secs);
    CHECK(chk_compare_tets(m.tet, NULL, m.nt, t2, NULL, n2, NULL, NULL,
                           msg) == 0, "tetgen twice differs: %s", msg);
    free(t2);
    free_view(&m);
    free(x);
}

/* The 8 corners of the unit cube plus interior points: the hull volume is
 * known (1), so the divergence-theorem reference and TetGen's tet volumes
 * are both checked against an independent number. */
static void test_cube_hull(void)
{
    int32_t n = 1008;
    double *x = uniform_points(n), sum = 0, ref = 0;
    char msg[CHK_MSG];
    for (int c = 0; c < 8; c++)
        for (int j = 0; j < 3; j++)
            x[3 * c + j] = (c >> j) & 1;
    for (int32_t i = 8; i < n; i++)
        for (int j = 0; j < 3; j++)
            x[3 * i + j] = 0.01 + 0.98 * x[3 * i + j];
    dl_mesh m;
    CHECK(tetgen_mesh(x, n, &m) == 0, "tetgen cube");
    CHECK(chk_delaunay(&m, CHK_HULL, msg) == 0, "cube: %s", msg);
    CHECK(chk_volume(&m, &sum, &ref, msg) == 0, "cube volume: %s", msg);
    CHECK(fabs(sum - 1.0) < 1e-12 && fabs(ref - 1.0) < 1e-12,
          "cube: tet volumes %.17g, boundary volume %.17g, expected 1", sum,
          ref);
    free_view(&m);
    free(x);
}

/* ---- broken meshes ---- */

typedef struct crn {
    int32_t v;
    int k[3];
} crn;

static void get_crn(const dl_mesh *m, int32_t t, int i, crn *c)
{
    c->v = m->tet[4 * t + i];
    for (int j = 0; j < 3; j++)
        c->k[j] = m->offset != NULL ? m->offset[12 * t + 3 * i + j] : 0;
}

static void crn_pos(const dl_mesh *m, const crn *c, double *p)
{
    for (int j = 0; j < 3; j++)
        p[j] = m->xyz[3 * c->v + j] + (m->periodic ? c->k[j] * m->box[j] : 0);
}

/* The tet across face i of t1 (opposite its vertex i): *t2, its apex, and
 * the translation delta with t2's corners = t1's corners + delta. */
static int find_nbr(const dl_mesh *m, int32_t t1, int i, int32_t *t2,
                    crn *apex, int *delta)
{
    crn f[3], g[4];
    for (int a = 0, n = 0; a < 4; a++)
        if (a != i)
            get_crn(m, t1, a, &f[n++]);
    for (int32_t t = 0; t < m->nt; t++) {
        if (t == t1)
            continue;
        for (int b = 0; b < 4; b++)
            get_crn(m, t, b, &g[b]);
        int used = 0, ok = 1, d[3] = {0, 0, 0};
        for (int a = 0; a < 3 && ok; a++) {
            int b = 0;
            while (b < 4 && g[b].v != f[a].v)
                b++;
            ok = b < 4;
            for (int j = 0; j < 3 && ok; j++) {
                if (a == 0)
                    d[j] = g[b].k[j] - f[a].k[j];
                ok = g[b].k[j] - f[a].k[j] == d[j];
            }
            used |= ok ? 1 << b : 0;
        }
        if (!ok)
            continue;
        int b = 0;
        while (used & (1 << b))
            b++;
        *t2 = t;
        *apex = g[b];
        for (int j = 0; j < 3; j++) {
            apex->k[j] -= d[j];
            delta[j] = d[j];
        }
        return 1;
    }
    return 0;
}

/* Moves the copy so that its smallest-index corner has offset 0; 0 when
 * another corner then leaves -1..1. */
static int canon_crn(crn *c)
{
    int m = 0;
    for (int i = 1; i < 4; i++)
        if (c[i].v < c[m].v)
            m = i;
    int base[3] = {c[m].k[0], c[m].k[1], c[m].k[2]};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++) {
            c[i].k[j] -= base[j];
            if (c[i].k[j] < -1 || c[i].k[j] > 1)
                return 0;
        }
    return 1;
}

static int crn_orient(const dl_mesh *m, const crn *c)
{
    double p[4][3];
    for (int i = 0; i < 4; i++)
        crn_pos(m, &c[i], p[i]);
    return ox_orient3d(p[0], p[1], p[2], p[3]);
}

static void put_tet(dl_mesh *m, int32_t t, const crn *c)
{
    for (int i = 0; i < 4; i++) {
        m->tet[4 * t + i] = c[i].v;
        for (int j = 0; j < 3 && m->offset != NULL; j++)
            m->offset[12 * t + 3 * i + j] = (int8_t)c[i].k[j];
    }
}

static int grow_one(dl_mesh *m)
{
    int32_t *t = realloc(m->tet, (size_t)(m->nt + 1) * 4 * sizeof *t);
    if (t == NULL)
        return 0;
    m->tet = t;
    if (m->offset != NULL) {
        int8_t *o = realloc(m->offset, (size_t)(m->nt + 1) * 12);
        if (o == NULL)
            return 0;
        m->offset = o;
    }
    m->nt++;
    return 1;
}

/* 2-3 flip of the face of t1 opposite vertex i, when the union of the two
 * tets is convex: a valid triangulation of the same region that is no
 * longer Delaunay. Returns 1 when done. */
static int try_flip(dl_mesh *m, int32_t t1, int i)
{
    int32_t t2;
    int delta[3];
    crn e, d, f[3], nt[3][4];
    if (!find_nbr(m, t1, i, &t2, &e, delta))
        return 0;
    get_crn(m, t1, i, &d);
    for (int a = 0, n = 0; a < 4; a++)
        if (a != i)
            get_crn(m, t1, a, &f[n++]);
    for (int s = 0; s < 3; s++) {
        nt[s][0] = f[s];
        nt[s][1] = f[(s + 1) % 3];
        nt[s][2] = d;
        nt[s][3] = e;
    }
    int s0 = crn_orient(m, nt[0]);
    for (int s = 0; s < 3; s++)
        if (s0 == 0 || crn_orient(m, nt[s]) != s0)
            return 0; /* de misses the triangle: union not convex */
    for (int s = 0; s < 3; s++) {
        if (!canon_crn(nt[s]))
            return 0;
        if (crn_orient(m, nt[s]) < 0) {
            crn t = nt[s][0];
            nt[s][0] = nt[s][1];
            nt[s][1] = t;
        }
        if (crn_orient(m, nt[s]) <= 0)
            return 0;
    }
    if (!grow_one(m))
        return 0;
    put_tet(m, t1, nt[0]);
    put_tet(m, t2, nt[1]);
    put_tet(m, m->nt - 1, nt[2]);
    return 1;
}

static int flip_somewhere(dl_mesh *m)
{
    for (int32_t t = m->nt / 2; t < m->nt; t++)
        for (int i = 0; i < 4; i++)
            if (try_flip(m, t, i))
                return 1;
    return 0;
}

static void copy_mesh(const dl_mesh *src, dl_mesh *dst)
{
    *dst = *src;
    dst->tet = malloc((size_t)src->nt * 4 * sizeof *dst->tet);
    memcpy(dst->tet, src->tet, (size_t)src->nt * 4 * sizeof *dst->tet);
    dst->offset = NULL;
    if (src->offset != NULL) {
        dst->offset = malloc((size_t)src->nt * 12);
        memcpy(dst->offset, src->offset, (size_t)src->nt * 12);
    }
}

static void remove_tet(dl_mesh *m, int32_t t)
{
    m->nt--;
    memmove(m->tet + 4 * t, m->tet + 4 * (t + 1),
            (size_t)(m->nt - t) * 4 * sizeof *m->tet);
    if (m->offset != NULL)
        memmove(m->offset + 12 * t, m->offset + 12 * (t + 1),
                (size_t)(m->nt - t) * 12);
}

/* A tet with every vertex well inside the unit cube. */
static int32_t interior_tet(const dl_mesh *m)
{
    for (int32_t t = 0; t < m->nt; t++) {
        int in = 1;
        for (int k = 0; k < 4; k++)
            for (int j = 0; j < 3; j++) {
                double x = m->xyz[3 * m->tet[4 * t + k] + j];
                in = in && x > 0.3 && x < 0.7;
            }
        if (in)
            return t;
    }
    return 0;
}

static void test_broken_bounded(void)
{
    char msg[CHK_MSG];
    int32_t n = 2000;
    double *x = uniform_points(n);
    dl_mesh m, b;
    CHECK(tetgen_mesh(x, n, &m) == 0, "tetgen");

    copy_mesh(&m, &b); /* flipped tet */
    int32_t t = b.tet[4 * 7];
    b.tet[4 * 7] = b.tet[4 * 7 + 1];
    b.tet[4 * 7 + 1] = t;
    CHECK(chk_orientation(&b, msg) == 1, "flipped tet not caught");
    CHECK(chk_delaunay(&b, CHK_HULL, msg) > 0, "flipped tet passes");
    free_view(&b);

    copy_mesh(&m, &b); /* interior tet removed: a cavity */
    remove_tet(&b, interior_tet(&b));
    CHECK(chk_faces(&b, CHK_HULL, msg) > 0, "removed tet not caught");
    CHECK(chk_delaunay(&b, CHK_HULL, msg) > 0, "removed tet passes");
    free_view(&b);

    copy_mesh(&m, &b); /* a tet listed twice */
    grow_one(&b);
    memcpy(b.tet + 4 * (b.nt - 1), b.tet + 4 * 3, 4 * sizeof *b.tet);
    CHECK(chk_faces(&b, 0, msg) > 0, "duplicate tet: faces pass");
    CHECK(chk_volume(&b, NULL, NULL, msg) > 0, "duplicate tet: volume ok");
    free_view(&b);

    copy_mesh(&m, &b); /* index out of range: reported, no crash */
    b.tet[4 * 5 + 2] = n + 3;
    CHECK(chk_delaunay(&b, CHK_HULL, msg) > 0, "bad index passes");
    free_view(&b);

    copy_mesh(&m, &b); /* a valid but non-Delaunay triangulation */
    CHECK(flip_somewhere(&b), "no flippable face found");
    CHECK(chk_orientation(&b, msg) == 0, "flip broke orientation: %s", msg);
    CHECK(chk_faces(&b, CHK_HULL, msg) == 0, "flip broke faces: %s", msg);
    CHECK(chk_volume(&b, NULL, NULL, msg) == 0, "flip volume: %s", msg);
    CHECK(chk_empty_sphere(&b, msg) > 0, "non-Delaunay flip not caught");
    long oa = 0, ob = 0;
    chk_compare_tets(m.tet, NULL, m.nt, b.tet, NULL, b.nt, &oa, &ob, msg);
    CHECK(oa == 2 && ob == 3, "compare after flip: %ld / %ld, want 2 / 3",
          oa, ob);
    free_view(&b);

    copy_mesh(&m, &b); /* vertex order rotated evenly, tets reversed */
    for (int32_t i = 0; i < b.nt; i++) {
        int32_t *q = b.tet + 4 * (b.nt - 1 - i), *s = m.tet + 4 * i;
        q[0] = s[1], q[1] = s[2], q[2] = s[0], q[3] = s[3];
    }
    CHECK(chk_delaunay(&b, CHK_HULL, msg) == 0, "relabelled: %s", msg);
    CHECK(chk_compare_tets(m.tet, NULL, m.nt, b.tet, NULL, b.nt, NULL,
                           NULL, msg) == 0, "relabelled differs: %s", msg);
    free_view(&b);
    free_view(&m);
    free(x);
}

/* ---- periodic ---- */

static void test_periodic_reference(void)
{
    char msg[CHK_MSG];
    double unit[3] = {1, 1, 1}, odd[3] = {2.0, 1.0, 1.5}, sum = 0;
    double *x = jittered_points(8, 0.3, 1);
    dl_mesh m;
    CHECK(periodic_mesh(x, 512, unit, &m) == 0, "tg periodic jittered");
    CHECK(chk_delaunay(&m, 0, msg) == 0, "periodic jittered: %s", msg);
    free_view(&m);
    free(x);

    x = uniform_points(1200);
    for (int32_t i = 0; i < 1200; i++)
        for (int j = 0; j < 3; j++)
            x[3 * i + j] *= odd[j];
    CHECK(periodic_mesh(x, 1200, odd, &m) == 0, "tg periodic box");
    CHECK(chk_delaunay(&m, 0, msg) == 0, "periodic box: %s", msg);
    CHECK(chk_volume(&m, &sum, NULL, msg) == 0 && fabs(sum - 3.0) < 1e-9,
          "periodic box volume %.17g, want 3", sum);
    free_view(&m);
    free(x);
}

/* A tet whose copy translated by +1 along x keeps offsets in -1..1. */
static int32_t shiftable_tet(const dl_mesh *m)
{
    for (int32_t t = 0; t < m->nt; t++) {
        int ok = 1;
        for (int k = 0; k < 4; k++)
            ok = ok && m->offset[12 * t + 3 * k] <= 0;
        if (ok)
            return t;
    }
    return 0;
}

static void shift_x(dl_mesh *m, int32_t t)
{
    for (int k = 0; k < 4; k++)
        m->offset[12 * t + 3 * k]++;
}

static void test_broken_periodic(void)
{
    char msg[CHK_MSG];
    double unit[3] = {1, 1, 1};
    double *x = jittered_points(8, 0.3, 1);
    dl_mesh m, b;
    CHECK(periodic_mesh(x, 512, unit, &m) == 0, "tg periodic");

    copy_mesh(&m, &b);
    remove_tet(&b, 11);
    CHECK(chk_faces(&b, 0, msg) > 0, "periodic: removed tet, faces pass");
    CHECK(chk_volume(&b, NULL, NULL, msg) > 0, "periodic: volume passes");
    free_view(&b);

    copy_mesh(&m, &b); /* the same tet again, one box over */
    int32_t t = shiftable_tet(&b);
    grow_one(&b);
    memcpy(b.tet + 4 * (b.nt - 1), b.tet + 4 * t, 4 * sizeof *b.tet);
    memcpy(b.offset + 12 * (b.nt - 1), b.offset + 12 * t, 12);
    shift_x(&b, b.nt - 1);
    CHECK(chk_faces(&b, 0, msg) > 0, "translated duplicate not caught");
    free_view(&b);

    copy_mesh(&m, &b); /* right tet, wrong copy */
    shift_x(&b, shiftable_tet(&b));
    CHECK(chk_faces(&b, 0, msg) > 0, "non-canonical copy not caught");
    CHECK(chk_volume(&b, NULL, NULL, msg) == 0, "translation kept volume");
    free_view(&b);

    copy_mesh(&m, &b);
    b.offset[12 * 4 + 5] = 2;
    CHECK(chk_orientation(&b, msg) > 0, "offset 2 not caught");
    free_view(&b);

    copy_mesh(&m, &b);
    CHECK(flip_somewhere(&b), "periodic: no flippable face");
    CHECK(chk_orientation(&b, msg) == 0, "periodic flip orient: %s", msg);
    CHECK(chk_faces(&b, 0, msg) == 0, "periodic flip faces: %s", msg);
    CHECK(chk_volume(&b, NULL, NULL, msg) == 0, "periodic flip: %s", msg);
    CHECK(chk_empty_sphere(&b, msg) > 0, "periodic flip not caught");
    long oa = 0, ob = 0;
    chk_compare_tets(m.tet, m.offset, m.nt, b.tet, b.offset, b.nt, &oa,
                     &ob, msg);
    CHECK(oa == 2 && ob == 3, "periodic compare: %ld / %ld", oa, ob);
    free_view(&b);

    copy_mesh(&m, &b); /* any copy compares equal to the canonical one */
    shift_x(&b, shiftable_tet(&b));
    CHECK(chk_compare_tets(m.tet, m.offset, m.nt, b.tet, b.offset, b.nt,
                           NULL, NULL, msg) == 0, "translated: %s", msg);
    free_view(&b);
    free_view(&m);
    free(x);
}

/* ---- nearest neighbours, impact, angles ---- */

static double brute_nn(const double *x, int32_t n, int32_t p, int periodic,
                       const double *box)
{
    long double best = INFINITY;
    for (int32_t q = 0; q < n; q++)
        for (int c = 0; c < (periodic ? 27 : 1); c++) {
            int k[3] = {c % 3 - 1, c / 3 % 3 - 1, c / 9 - 1};
            long double d2 = 0;
            if (q == p && (!periodic || c == 13))
                continue;
            for (int j = 0; j < 3; j++) {
                double y = x[3 * q + j] + (periodic ? k[j] * box[j] : 0);
                long double d = (long double)y - x[3 * p + j];
                d2 += d * d;
            }
            if (d2 < best)
                best = d2;
        }
    return (double)sqrtl(best);
}

static void test_nn(void)
{
    double unit[3] = {1, 1, 1}, box[3] = {1.0, 0.5, 2.0};
    for (int periodic = 0; periodic < 2; periodic++)
        for (int n = 2; n <= 700; n += 349) {
            const double *b = periodic && n > 2 ? box : unit;
            double *x = uniform_points(n), *nn = malloc(n * sizeof *nn);
            int bad = 0;
            for (int32_t i = 0; i < n; i++)
                for (int j = 0; j < 3; j++)
                    x[3 * i + j] *= b[j];
            CHECK(chk_nn(x, n, periodic, b, nn) == 0, "chk_nn failed");
            for (int32_t p = 0; p < n; p++)
                bad += fabs(nn[p] - brute_nn(x, n, p, periodic, b))
                     > 1e-15 * nn[p];
            CHECK(bad == 0, "periodic %d, n %d: %d N(p) differ from brute "
                  "force", periodic, n, bad);
            free(x);
            free(nn);
        }
}

/* Moves every point by frac * phi * N(p) in a random direction (wrapped
 * when periodic). */
static double *moved_points(const double *x, int32_t n, int periodic,
                            const double *nn, double amount)
{
    double *y = malloc((size_t)n * 3 * sizeof *y);
    for (int32_t p = 0; p < n; p++) {
        double u[3];
        random_unit_vector(u);
        for (int j = 0; j < 3; j++) {
            double v = x[3 * p + j] + amount * nn[p] * u[j];
            if (periodic) {
                v -= floor(v);
                v = v < 1.0 ? v : 0.0;
            }
            y[3 * p + j] = v;
        }
    }
    return y;
}

static void test_impact(void)
{
    char msg[CHK_MSG];
    double unit[3] = {1, 1, 1}, ratio = 0;
    int32_t n = 800;
    for (int periodic = 0; periodic < 2; periodic++) {
        double *x = uniform_points(n), *nn = malloc(n * sizeof *nn);
        chk_nn(x, n, periodic, unit, nn);
        double *y = moved_points(x, n, periodic, nn, 0.2 * 0.999);
        CHECK(chk_impact(x, y, n, periodic, unit, 0.2, &ratio, msg) == 0,
              "periodic %d: small moves refused: %s", periodic, msg);
        CHECK(ratio > 0.19 && ratio < 0.2, "max ratio %.17g", ratio);
        CHECK(chk_impact(x, y, n, periodic, unit, 0.19, NULL, msg) > 0,
              "periodic %d: phi 0.19 must fail", periodic);
        for (int j = 0; j < 3; j++)
            y[3 * 9 + j] = x[3 * 9 + j];
        y[3 * 9] += 0.201 * nn[9];
        if (periodic && y[3 * 9] >= 1.0)
            y[3 * 9] -= 1.0;
        CHECK(chk_impact(x, y, n, periodic, unit, 0.2, NULL, msg) == 1,
              "periodic %d: one big move not caught alone", periodic);
        free(x);
        free(y);
        free(nn);
    }
    /* across the periodic boundary: torus distance, not the raw one */
    double a[12] = {0.999, 0.5, 0.5, 0.2, 0.5, 0.5, 0.5, 0.2, 0.7,
                    0.5, 0.8, 0.1};
    double b[12];
    memcpy(b, a, sizeof b);
    b[0] = 0.0005; /* moved by 0.0015 through x = 1 */
    CHECK(chk_impact(a, b, 4, 1, unit, 0.01, &ratio, msg) == 0,
          "wrap move refused: %s", msg);
    CHECK(chk_impact(a, b, 4, 0, unit, 0.01, NULL, msg) == 1,
          "bounded: the same move is large");
}

static void test_dihedral(void)
{
    double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0};
    double z[3] = {0, 0, 1}, f[3] = {0.3, 0.3, 0};
    double r[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    double reg = acos(1.0 / 3.0) * 180.0 / M_PI;
    double corner = acos(1.0 / sqrt(3.0)) * 180.0 / M_PI;
    double a = chk_tet_min_dihedral(r[0], r[1], r[2], r[3]);
    CHECK(fabs(a - reg) < 1e-12, "regular tet: %.17g, want %.17g", a, reg);
    a = chk_tet_min_dihedral(o, x, y, z);
    CHECK(fabs(a - corner) < 1e-12, "corner tet: %.17g, want %.17g", a,
          corner);
    a = chk_tet_min_dihedral(o, x, y, f);
    CHECK(a == 0.0, "flat tet: %.17g", a);
}

int main(void)
{
    test_predicate_basics();
    test_predicates_integer();
    test_predicates_near_degenerate();
    test_search_ball();
    test_tetgen_bounded();
    test_cube_hull();
    test_broken_bounded();
    test_periodic_reference();
    test_broken_periodic();
    test_nn();
    test_impact();
    test_dihedral();
    TEST_REPORT("test_oracle");
}
