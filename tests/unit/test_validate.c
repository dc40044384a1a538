/* test_validate.c: refusal of bad point sets (validate.h). Each bad-input
 * class gets its code and a message naming the place; exactness is probed
 * with points one unit in the last place off a line or plane. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "clean.h"
#include "gen.h"
#include "mesh.h"
#include "predicates.h"
#include "testhelp.h"
#include "validate.h"

static uint64_t lcg = 12345;
static double urand(void)
{
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(lcg >> 11) * 0x1p-53;
}

static double *random_points(int32_t n)
{
    double *p = malloc(sizeof *p * 3 * (size_t)n);
    for (int64_t i = 0; i < 3 * (int64_t)n; i++)
        p[i] = urand();
    return p;
}

static void expect(const double *xyz, int32_t np, int periodic,
                   const double *box, int code, const char *needle,
                   const char *what)
{
    dl_err err = { 0 };
    int rc = dl_validate_points(xyz, np, periodic, box, &err);
    if (code == DL_OK) {
        CHECK(rc == DL_OK && err.code == DL_OK, "%s: rc %d '%s'", what, rc,
              err.msg);
        return;
    }
    CHECK(rc == code && err.code == code, "%s: rc %d, want %d ('%s')", what,
          rc, code, err.msg);
    CHECK(strstr(err.msg, needle) != NULL, "%s: message '%s' lacks '%s'",
          what, err.msg, needle);
    /* a NULL err is allowed and gives the same code */
    CHECK(dl_validate_points(xyz, np, periodic, box, NULL) == code,
          "%s: different code without err", what);
}

static void test_counts(void)
{
    double *p = random_points(10);
    expect(p, 3, 0, NULL, DL_EINPUT, "need at least 4 points, got 3",
           "three points");
    expect(p, 0, 0, NULL, DL_EINPUT, "got 0", "no points");
    expect(p, -1, 1, NULL, DL_EINPUT, "got -1", "negative count");
    expect(NULL, 10, 0, NULL, DL_EINPUT, "points", "NULL array");
    expect(p, 4, 0, NULL, DL_OK, "", "four random points");
    free(p);
}

static void test_numbers(void)
{
    double *p = random_points(50);
    p[3 * 3 + 1] = NAN;
    expect(p, 50, 0, NULL, DL_EINPUT, "points[3][1] = nan: not a finite "
           "number", "nan");
    p[3 * 3 + 1] = 0.5;
    p[3 * 2 + 0] = INFINITY;
    expect(p, 50, 0, NULL, DL_EINPUT, "points[2][0] = inf: not a finite",
           "inf");
    p[3 * 2 + 0] = -INFINITY;
    expect(p, 50, 1, NULL, DL_EINPUT, "points[2][0] = -inf", "-inf periodic");
    p[3 * 2 + 0] = 0.5;
    p[3 * 1 + 2] = -0x1p110;
    expect(p, 50, 0, NULL, DL_EINPUT, "points[1][2] = -1.29807", "too big");
    /* a set spread at the limit's scale, one coordinate on it (a lone
     * point that far would make all the others near-duplicates) */
    for (int i = 0; i < 150; i++)
        p[i] *= DL_COORD_MAX;
    p[3 * 1 + 2] = DL_COORD_MAX;
    expect(p, 50, 0, NULL, DL_OK, "", "at the coordinate limit");
    p[3 * 1 + 2] = -DL_COORD_MAX;
    expect(p, 50, 0, NULL, DL_OK, "", "at minus the coordinate limit");
    /* the first bad entry is named, and input errors come before geometry */
    for (int i = 0; i < 150; i++)
        p[i] /= DL_COORD_MAX;
    memcpy(p + 3 * 9, p + 3 * 8, 3 * sizeof *p);
    p[3 * 30 + 2] = NAN;
    p[3 * 40 + 0] = NAN;
    expect(p, 50, 0, NULL, DL_EINPUT, "points[30][2]", "first of two");
    free(p);
}

static void test_periodic_box(void)
{
    double *p = random_points(60);
    expect(p, 60, 1, NULL, DL_OK, "", "unit box by default");
    p[3 * 5 + 2] = 1.0;
    expect(p, 60, 1, NULL, DL_EINPUT, "points[5][2] = 1: outside the "
           "periodic box [0, 1)", "x = 1");
    expect(p, 60, 0, NULL, DL_OK, "", "x = 1 bounded");
    p[3 * 5 + 2] = -1e-20;
    expect(p, 60, 1, NULL, DL_EINPUT, "points[5][2] = -9.99", "tiny negative");
    p[3 * 5 + 2] = -0.0;
    expect(p, 60, 1, NULL, DL_OK, "", "negative zero");
    double box[3] = { 2, 3, 4 };
    for (int32_t i = 0; i < 60; i++)
        for (int j = 0; j < 3; j++)
            p[3 * i + j] = urand() * box[j];
    expect(p, 60, 1, box, DL_OK, "", "box 2 3 4");
    p[3 * 7 + 0] = 2.5;
    expect(p, 60, 1, box, DL_EINPUT, "points[7][0] = 2.5: outside the "
           "periodic box [0, 2)", "outside box 2");
    p[3 * 7 + 0] = 1.5;
    double bad[4][3] = { { 1, 0, 1 }, { 1, NAN, 1 }, { -1, 1, 1 },
                         { 1, 1, INFINITY } };
    const char *name[4] = { "box[1] = 0", "box[1] = nan", "box[0] = -1",
                            "box[2] = inf" };
    for (int k = 0; k < 4; k++)
        expect(p, 60, 1, bad[k], DL_EINPUT, name[k], name[k]);
    free(p);
}

static void test_duplicates(void)
{
    double *p = random_points(100);
    memcpy(p + 3 * 40, p + 3 * 12, 3 * sizeof *p);
    char want[160];
    snprintf(want, sizeof want, "points[12] and points[40] are duplicates "
             "(both at (%.17g, %.17g, %.17g))", p[36], p[37], p[38]);
    expect(p, 100, 0, NULL, DL_EGEOM, want, "duplicate");
    expect(p, 100, 1, NULL, DL_EGEOM, want, "duplicate periodic");
    /* near: 1e-13 apart in a set whose diagonal is about 1.7 */
    p[3 * 40 + 1] += 1e-13;
    expect(p, 100, 0, NULL, DL_EGEOM, "points[12] and points[40] are closer "
           "than 1e-12 of the bounding-box diagonal", "near duplicate");
    /* 1e-10 apart is fine */
    p[3 * 40 + 1] = p[3 * 12 + 1] + 1e-10;
    expect(p, 100, 0, NULL, DL_OK, "", "close but not too close");
    /* the torus joins the faces: 2e-14 apart across x = 0 */
    p[3 * 40 + 1] = 0.25;
    p[3 * 12 + 0] = 1e-14;
    p[3 * 40 + 0] = 1.0 - 1e-14;
    p[3 * 12 + 1] = 0.25;
    p[3 * 12 + 2] = p[3 * 40 + 2];
    expect(p, 100, 0, NULL, DL_OK, "", "across a face, bounded");
    expect(p, 100, 1, NULL, DL_EGEOM, "points[12] and points[40] are closer "
           "than 1e-12 of the box diagonal", "across a face, periodic");
    /* and across a corner */
    for (int j = 0; j < 3; j++) {
        p[3 * 12 + j] = 3e-15;
        p[3 * 40 + j] = 1.0 - 3e-15;
    }
    expect(p, 100, 1, NULL, DL_EGEOM, "on the torus", "across a corner");
    free(p);
}

static void test_duplicates_scaled(void)
{
    double *p = random_points(200);
    for (int i = 0; i < 600; i++)
        p[i] = p[i] * 1e-20 + 1e-21;
    expect(p, 200, 0, NULL, DL_OK, "", "tiny set");
    p[3 * 150 + 0] = p[3 * 20 + 0] + 1e-35;
    p[3 * 150 + 1] = p[3 * 20 + 1];
    p[3 * 150 + 2] = p[3 * 20 + 2];
    expect(p, 200, 0, NULL, DL_EGEOM, "points[20] and points[150] are closer",
           "tiny set, near pair");
    /* below the predicates' range (predicates.h): refused, not guessed at */
    p[3 * 150 + 0] = 1e-200;
    expect(p, 200, 0, NULL, DL_EINPUT, "points[150][0] = "
           "9.9999999999999998e-201: nonzero but below 1e-30",
           "below DL_COORD_MIN");
    p[3 * 150 + 0] = -DL_COORD_MIN;
    expect(p, 200, 0, NULL, DL_OK, "", "at minus DL_COORD_MIN");
    p[3 * 150 + 0] = 0.0;
    expect(p, 200, 0, NULL, DL_OK, "", "zero is fine");
    for (int i = 0; i < 600; i++)
        p[i] = urand() * 2e29 - 1e29;
    expect(p, 200, 0, NULL, DL_OK, "", "huge set");
    p[3 * 9 + 2] = p[3 * 3 + 2] * (1 + 1e-15);
    p[3 * 9 + 1] = p[3 * 3 + 1];
    p[3 * 9 + 0] = p[3 * 3 + 0];
    expect(p, 200, 0, NULL, DL_EGEOM, "points[3] and points[9]",
           "huge set, near pair");
    free(p);
}

/* Many points in one tiny cluster (the grid's worst case) and all points
 * equal: refused at once. */
static void test_clusters(void)
{
    int32_t n = 20000;
    double *p = random_points(n);
    for (int32_t i = 4; i < n; i++)
        for (int j = 0; j < 3; j++)
            p[3 * i + j] = 0.5 + (urand() - 0.5) * 1e-13;
    expect(p, n, 0, NULL, DL_EGEOM, "are closer than", "cluster");
    for (int64_t i = 0; i < 3 * (int64_t)n; i++)
        p[i] = 0.25;
    expect(p, n, 0, NULL, DL_EGEOM, "points[0] and points[1] are duplicates",
           "all equal");
    expect(p, n, 1, NULL, DL_EGEOM, "points[0] and points[1] are duplicates",
           "all equal periodic");
    free(p);
}

static void test_degenerate(void)
{
    enum { N = 120 };
    double p[3 * N];
    /* a line through (0.5, 0.25, 1) along (1, 0.5, 0.25): exact dyadics */
    for (int i = 0; i < N; i++) {
        double t = (double)((i * 37) % N) - 60.0;
        p[3 * i + 0] = 0.5 + t;
        p[3 * i + 1] = 0.25 + 0.5 * t;
        p[3 * i + 2] = 1.0 + 0.25 * t;
    }
    expect(p, N, 0, NULL, DL_EGEOM, "all 120 points are collinear",
           "collinear");
    /* one point an ulp off the line: coplanar, not collinear */
    p[3 * 77 + 1] = nextafter(p[3 * 77 + 1], 1e9);
    expect(p, N, 0, NULL, DL_EGEOM, "all 120 points are coplanar",
           "an ulp off the line");
    /* the plane z = x/2 + y/4, points on a grid of dyadics */
    for (int i = 0; i < N; i++) {
        double x = (double)(i % 11) - 5.0, y = (double)(i / 11) * 0.5;
        p[3 * i + 0] = x;
        p[3 * i + 1] = y;
        p[3 * i + 2] = 0.5 * x + 0.25 * y + 3.0;
    }
    expect(p, N, 0, NULL, DL_EGEOM, "all 120 points are coplanar",
           "coplanar");
    expect(p, 13, 0, NULL, DL_EGEOM, "all 13 points are coplanar",
           "thirteen coplanar");
    expect(p, 4, 0, NULL, DL_EGEOM, "all 4 points are collinear",
           "four collinear");
    /* one point an ulp off the plane: a valid 3D set */
    p[3 * 60 + 2] = nextafter(p[3 * 60 + 2], 1e9);
    expect(p, N, 0, NULL, DL_OK, "", "an ulp off the plane");
}

static void test_good_sets(void)
{
    const dl_gen_kind kinds[] = { DL_GEN_GRID, DL_GEN_JITTERED,
                                  DL_GEN_POISSON, DL_GEN_UNIFORM };
    for (int k = 0; k < 4; k++)
        for (int per = 0; per <= 1; per++) {
            double *xyz;
            int32_t np;
            dl_err err = { 0 };
            if (dl_gen_points(kinds[k], 5000, 0.3, per, 9, &xyz, &np, &err)
                != DL_OK) {
                CHECK(0, "gen: %s", err.msg);
                continue;
            }
            char what[48];
            snprintf(what, sizeof what, "generated kind %d periodic %d", k,
                     per);
            expect(xyz, np, per, NULL, DL_OK, "", what);
            free(xyz);
        }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A million points: must pass; the time is printed, not asserted. */
static void test_large(void)
{
    int32_t n = test_fast() ? 100000 : 1000000;
    for (int per = 0; per <= 1; per++) {
        double *xyz;
        int32_t np;
        dl_err err = { 0 };
        dl_gen_kind kind = per ? DL_GEN_JITTERED : DL_GEN_UNIFORM;
        if (dl_gen_points(kind, n, 0.3, per, 4, &xyz, &np, &err) != DL_OK) {
            CHECK(0, "gen: %s", err.msg);
            continue;
        }
        double t0 = now();
        int rc = dl_validate_points(xyz, np, per, NULL, &err);
        double t1 = now();
        CHECK(rc == DL_OK, "large set: %s", err.msg);
        printf("validate %d %s points: %.3f s\n", (int)np,
               per ? "periodic jittered" : "uniform", t1 - t0);
        /* and a duplicate near the end is still found */
        memcpy(xyz + 3 * (int64_t)(np - 1), xyz + 3 * (int64_t)(np / 2),
               3 * sizeof *xyz);
        char want[64];
        snprintf(want, sizeof want, "points[%d] and points[%d] are "
                 "duplicates", (int)(np / 2), (int)(np - 1));
        expect(xyz, np, per, NULL, DL_EGEOM, want, "large set, duplicate");
        free(xyz);
    }
}

/* A mesh of nt tets over np points, indices i, i+1, i+2, i+3 (mod np). */
static dl_mesh make_mesh(int32_t np, int32_t nt, int periodic)
{
    dl_mesh m;
    memset(&m, 0, sizeof m);
    m.np = np;
    m.nt = nt;
    m.xyz = calloc(3 * (size_t)np, sizeof *m.xyz);
    m.tet = malloc(4 * (size_t)nt * sizeof *m.tet);
    for (int32_t t = 0; t < nt; t++)
        for (int k = 0; k < 4; k++)
            m.tet[4 * t + k] = (t + k) % np;
    m.periodic = periodic;
    m.box[0] = m.box[1] = m.box[2] = 1.0;
    if (periodic)
        m.offset = calloc(12 * (size_t)nt, sizeof *m.offset);
    return m;
}

static void expect_mesh(const dl_mesh *m, int code, const char *msg,
                        const char *what)
{
    dl_err err = { 0 };
    int rc = dl_mesh_validate(m, &err);
    CHECK(rc == code && err.code == code, "%s: rc %d '%s'", what, rc,
          err.msg);
    if (code != DL_OK)
        CHECK(strcmp(err.msg, msg) == 0, "%s: message '%s', want '%s'",
              what, err.msg, msg);
    CHECK(dl_mesh_validate(m, NULL) == code, "%s: without err", what);
}

static void test_mesh(void)
{
    dl_mesh m = make_mesh(5000, 40, 0);
    expect_mesh(&m, DL_OK, "", "good mesh");
    m.tet[4 * 17 + 2] = 9001;
    expect_mesh(&m, DL_EINPUT, "tetrahedra[17][2] = 9001: index out of range "
                "(n_points = 5000)", "index too large");
    m.tet[4 * 17 + 2] = -1;
    expect_mesh(&m, DL_EINPUT, "tetrahedra[17][2] = -1: index out of range "
                "(n_points = 5000)", "negative index");
    m.tet[4 * 17 + 2] = m.tet[4 * 17 + 0];
    expect_mesh(&m, DL_EINPUT, "tetrahedra[17][2] = 17: repeats "
                "tetrahedra[17][0]", "repeated vertex");
    m.tet[4 * 17 + 2] = 19;
    m.tet[4 * 3 + 3] = 5000;
    expect_mesh(&m, DL_EINPUT, "tetrahedra[3][3] = 5000: index out of range "
                "(n_points = 5000)", "first bad entry");
    m.tet[4 * 3 + 3] = 6;
    m.nt = -2;
    expect_mesh(&m, DL_EINPUT, "n_tetrahedra = -2: must not be negative",
                "negative count");
    m.nt = 40;
    dl_mesh_free(&m);
    CHECK(m.xyz == NULL && m.tet == NULL && m.np == 0 && m.nt == 0,
          "dl_mesh_free leaves a zeroed struct");
    dl_mesh_free(NULL);
    dl_mesh_free(&m);

    m = make_mesh(100, 30, 1);
    expect_mesh(&m, DL_OK, "", "good periodic mesh");
    m.offset[12 * 7 + 3 * 2 + 1] = 2;
    expect_mesh(&m, DL_EINPUT, "offsets[7][2][1] = 2: must be -1, 0 or 1",
                "offset 2");
    m.offset[12 * 7 + 3 * 2 + 1] = -1;
    expect_mesh(&m, DL_OK, "", "offset -1");
    m.box[1] = 0.0;
    expect_mesh(&m, DL_EINPUT, "box[1] = 0: must be positive and finite",
                "zero box");
    m.box[1] = 1.0;
    int8_t *off = m.offset;
    m.offset = NULL;
    expect_mesh(&m, DL_EINPUT, "offsets: missing for a periodic mesh "
                "(n_tetrahedra = 30)", "no offsets");
    m.offset = off;
    /* vertex positions: the point plus offset times box */
    m.xyz[3 * 9 + 0] = 0.25;
    m.xyz[3 * 9 + 1] = 0.5;
    m.xyz[3 * 9 + 2] = 0.75;
    m.box[0] = 2.0;
    m.box[1] = 3.0;
    m.box[2] = 4.0;
    int8_t o[3] = { 1, -1, 0 };
    memcpy(m.offset + 12 * 7 + 3 * 2, o, 3);
    double v[3];
    dl_mesh_vertex(&m, 7, 2, v);
    CHECK(m.tet[4 * 7 + 2] == 9 && v[0] == 2.25 && v[1] == -2.5
          && v[2] == 0.75, "periodic vertex (%g, %g, %g)", v[0], v[1], v[2]);
    m.periodic = 0;
    dl_mesh_vertex(&m, 7, 2, v);
    CHECK(v[0] == 0.25 && v[1] == 0.5 && v[2] == 0.75,
          "bounded vertex ignores offsets (%g, %g, %g)", v[0], v[1], v[2]);
    dl_mesh_free(&m);
    CHECK(dl_mesh_validate(NULL, NULL) == DL_EINPUT, "NULL mesh");
}

/* Are m's tets strictly ascending by vertices, then offsets (the order
 * dl_mesh_sort promises, which is unique for distinct tets)? */
static int ascending(const dl_mesh *m)
{
    for (int32_t t = 1; t < m->nt; t++) {
        int c = 0;
        for (int k = 0; k < 4 && c == 0; k++) {
            int32_t x = m->tet[4 * (t - 1) + k], y = m->tet[4 * t + k];
            c = (x > y) - (x < y);
        }
        if (c == 0 && m->offset != NULL)
            c = memcmp(m->offset + 12 * (t - 1), m->offset + 12 * t, 12);
        if (c >= 0)
            return 0;
    }
    return 1;
}

/* dl_mesh_sort: the same bytes from any rotation and order of the same
 * tets, orientation kept, tets ascending with the least vertex first. */
static void test_mesh_sort(void)
{
    for (int periodic = 0; periodic <= 1; periodic++) {
        double *x = NULL;
        int32_t np = 0;
        dl_err err;
        dl_mesh a, b;
        static const double box[3] = {1, 1, 1};
        if (dl_gen_points(DL_GEN_JITTERED, 600, 0.3, periodic, 5, &x, &np,
                          &err) != DL_OK ||
            dl_delaunay(x, np, periodic, box, &a, &err) != DL_OK) {
            CHECK(0, "setup: %s", err.msg);
            free(x);
            return;
        }
        dl_delaunay(x, np, periodic, box, &b, &err);
        /* b: each tet turned by an even permutation, the tets shuffled */
        static const int even[12][4] = {
            {0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 0, 3, 2},
            {1, 2, 0, 3}, {1, 3, 2, 0}, {2, 0, 1, 3}, {2, 1, 3, 0},
            {2, 3, 0, 1}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 2, 1, 0}};
        uint32_t st = 12345;
        for (int32_t t = 0; t < b.nt; t++) {
            st = st * 1664525u + 1013904223u;
            int32_t u = (int32_t)((st >> 8) % (uint32_t)(t + 1));
            int32_t v[4], w[4];
            int8_t o[12], q[12];
            const int *p = even[(st >> 4) % 12];
            memcpy(v, b.tet + 4 * t, sizeof v);
            memcpy(w, b.tet + 4 * u, sizeof w);
            for (int k = 0; k < 4; k++)
                b.tet[4 * t + k] = v[p[k]];
            memcpy(b.tet + 4 * u, b.tet + 4 * t, sizeof v);
            memcpy(b.tet + 4 * t, w, sizeof w);
            if (periodic) {
                memcpy(o, b.offset + 12 * t, 12);
                memcpy(q, b.offset + 12 * u, 12);
                for (int k = 0; k < 4; k++)
                    memcpy(b.offset + 12 * t + 3 * k, o + 3 * p[k], 3);
                memcpy(b.offset + 12 * u, b.offset + 12 * t, 12);
                memcpy(b.offset + 12 * t, q, 12);
            }
        }
        /* one thread for a, two for b: the bytes may not depend on it */
        CHECK(dl_mesh_sort(&a, 1) == DL_OK && dl_mesh_sort(&b, 2) == DL_OK,
              "sort");
        CHECK(a.nt == b.nt && memcmp(a.tet, b.tet, 16 * (size_t)a.nt) == 0 &&
              (!periodic || memcmp(a.offset, b.offset, 12 * (size_t)a.nt) ==
                                0),
              "periodic %d: the same bytes from a shuffled copy", periodic);
        int bad = 0;
        for (int32_t t = 0; t < a.nt; t++) {
            double p[4][3];
            for (int k = 0; k < 4; k++)
                dl_mesh_vertex(&a, t, k, p[k]);
            const int32_t *v = a.tet + 4 * t;
            bad += dl_orient3d(p[0], p[1], p[2], p[3]) <= 0 ||
                   v[0] > v[1] || v[0] > v[2] || v[0] > v[3] ||
                   v[1] > v[2] || v[1] > v[3] || (t > 0 && v[-4] > v[0]);
        }
        CHECK(bad == 0, "periodic %d: %d tets badly oriented or out of "
              "order", periodic, bad);
        CHECK(ascending(&a), "periodic %d: tets not strictly ascending",
              periodic);
        dl_mesh_free(&a);
        dl_mesh_free(&b);
        free(x);
    }
}

/* dl_mesh_sort on tets (not a mesh: sorting looks at indices only) where
 * one vertex is the least of many, and then with an index out of range:
 * both must still come out strictly ascending, turned least first. */
static void test_mesh_sort_runs(void)
{
    enum { NT = 300, NP = 40 };
    static const int even[4][4] = {
        {0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};
    for (int wild = 0; wild <= 1; wild++) {
        dl_mesh m = {0};
        m.np = NP;
        m.nt = NT;
        m.tet = malloc(4 * sizeof *m.tet * NT);
        int32_t t = 0;
        /* distinct triples a < b < c of 6..NP-1, least vertex 0 for the
         * first 200 tets, then 1..5; stored turned and in reverse */
        for (int32_t a = 6; a < NP && t < NT; a++)
            for (int32_t b = a + 1; b < NP && t < NT; b++)
                for (int32_t c = b + 1; c < NP && t < NT; c++, t++) {
                    int32_t v[4] = {t < 200 ? 0 : 1 + t % 5, a, b, c};
                    int32_t *w = m.tet + 4 * (NT - 1 - t);
                    for (int k = 0; k < 4; k++)
                        w[k] = v[even[t % 4][k]];
                }
        if (wild)
            m.tet[4 * 7 + 2] = NP + 5; /* out of range: one qsort */
        CHECK(dl_mesh_sort(&m, 2) == DL_OK && ascending(&m),
              "wild %d: tets not strictly ascending", wild);
        int first = 1;
        for (int32_t u = 0; u < NT; u++) {
            const int32_t *v = m.tet + 4 * u;
            first &= v[0] < v[1] && v[0] < v[2] && v[0] < v[3] &&
                     v[1] < v[2] && v[1] < v[3];
        }
        CHECK(first, "wild %d: a tet not turned least first", wild);
        free(m.tet);
    }
}

int main(void)
{
    test_counts();
    test_numbers();
    test_periodic_box();
    test_duplicates();
    test_duplicates_scaled();
    test_clusters();
    test_degenerate();
    test_good_sets();
    test_mesh();
    test_mesh_sort();
    test_mesh_sort_runs();
    test_large();
    TEST_REPORT("test_validate");
}
