/* test_delaunay.c: dl_delaunay on bounded sets, judged by the independent
 * oracles: TetGen's Delaunay of the same points (same set of tets in
 * general position) and the exact checkers of tests/oracle (orientation,
 * face matching, convex hull, volumes, empty circumspheres). Degenerate
 * inputs (grids, coplanar hull faces) have no unique Delaunay, so there
 * only the checkers judge. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clean.h"
#include "gen.h"
#include "testhelp.h"
#include "../oracle/check.h"
#include "../oracle/tetgen_bridge.h"

static const double UNIT[3] = {1, 1, 1};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double *gen(dl_gen_kind kind, int64_t n, uint64_t seed, int32_t *np)
{
    double *x = NULL;
    dl_err e = {0, ""};
    int rc = dl_gen_points(kind, n, 0.3, 0, seed, &x, np, &e);
    CHECK(rc == DL_OK && x != NULL, "gen kind %d n %lld: %s", (int)kind,
          (long long)n, e.msg);
    return rc == DL_OK ? x : NULL;
}

/* dl_delaunay with the output-form checks every bounded run must pass. */
static int delaunay(const double *x, int32_t np, dl_mesh *m,
                    const char *label)
{
    dl_err e = {0, ""};
    int rc = dl_delaunay(x, np, 0, UNIT, m, &e);
    CHECK(rc == DL_OK, "%s: dl_delaunay: %d %s", label, rc, e.msg);
    if (rc != DL_OK)
        return 0;
    dl_err ve = {0, ""};
    CHECK(dl_mesh_validate(m, &ve) == DL_OK, "%s: output fails "
          "dl_mesh_validate: %s", label, ve.msg);
    CHECK(m->np == np && !m->periodic && m->offset == NULL && m->nt > 0,
          "%s: output form: np %d nt %d periodic %d", label, (int)m->np,
          (int)m->nt, m->periodic);
    CHECK(m->xyz != NULL && memcmp(m->xyz, x, 3 * sizeof *x * np) == 0,
          "%s: output points differ from the input", label);
    return m->np == np && m->xyz != NULL;
}

/* Quality from core/quality against the oracle's own dihedral angles. */
static void check_quality(const dl_mesh *m, const char *label)
{
    dl_quality q;
    dl_mesh_quality(m, &q);
    double mine = chk_min_dihedral(m, NULL);
    CHECK(q.n_tets == m->nt, "%s: quality counts %lld tets of %d", label,
          (long long)q.n_tets, (int)m->nt);
    CHECK(fabs(q.min_dihedral.min - mine) < 1e-6, "%s: min dihedral %.17g, "
          "oracle %.17g", label, q.min_dihedral.min, mine);
}

/* The full judgement of one general-position set. */
static void versus_tetgen(const double *x, int32_t np, const char *label)
{
    char msg[CHK_MSG] = "";
    dl_mesh m, tg;
    memset(&m, 0, sizeof m);
    double t0 = now();
    if (!delaunay(x, np, &m, label)) {
        dl_mesh_free(&m);
        return;
    }
    double t1 = now(), tsec = 0;
    long bad = chk_delaunay(&m, CHK_HULL, msg);
    CHECK(bad == 0, "%s: %ld violations: %s", label, bad, msg);
    memset(&tg, 0, sizeof tg);
    tg.np = np;
    tg.xyz = (double *)x;
    CHECK(tg_delaunay(x, np, &tg.tet, &tg.nt, &tsec) == 0, "%s: tetgen",
          label);
    long oa = 0, ob = 0;
    bad = chk_compare_tets(m.tet, NULL, m.nt, tg.tet, NULL, tg.nt, &oa, &ob,
                           msg);
    CHECK(bad == 0, "%s: %ld tets only in ours, %ld only in TetGen's: %s",
          label, oa, ob, msg);
    double vm = 0, vt = 0;
    chk_volume(&m, &vm, NULL, NULL);
    chk_volume(&tg, &vt, NULL, NULL);
    CHECK(fabs(vm - vt) <= 1e-12 * vt, "%s: volume %.17g, TetGen %.17g",
          label, vm, vt);
    check_quality(&m, label);
    printf("%-22s %7d points %8d tets: ours %.3f s, TetGen %.3f s\n", label,
           (int)np, (int)m.nt, t1 - t0, tsec);
    free(tg.tet);
    dl_mesh_free(&m);
}

static void test_families(void)
{
    int fast = test_fast();
    static const struct { dl_gen_kind kind; int64_t n; const char *name; }
    sets[] = {
        {DL_GEN_UNIFORM, 10, "uniform"}, {DL_GEN_UNIFORM, 100, "uniform"},
        {DL_GEN_UNIFORM, 5000, "uniform"}, {DL_GEN_UNIFORM, 50000, "uniform"},
        /* past 2^16 points: the last rounds are built in two regions */
        {DL_GEN_UNIFORM, 100000, "uniform"},
        {DL_GEN_JITTERED, 100, "jittered"},
        {DL_GEN_JITTERED, 5000, "jittered"},
        {DL_GEN_POISSON, 100, "poisson"}, {DL_GEN_POISSON, 5000, "poisson"},
        {DL_GEN_POISSON, 20000, "poisson"}};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++) {
        int64_t n = fast && sets[i].n > 5000 ? 5000 : sets[i].n;
        int32_t np = 0;
        char label[64];
        double *x = gen(sets[i].kind, n, 1000 + i, &np);
        snprintf(label, sizeof label, "%s %lld", sets[i].name, (long long)n);
        if (x != NULL)
            versus_tetgen(x, np, label);
        free(x);
    }
}

/* Volume of the bounding box of the points: the hull of a full grid. */
static double bbox_volume(const double *x, int32_t np)
{
    double v = 1;
    for (int j = 0; j < 3; j++) {
        double lo = x[j], hi = x[j];
        for (int32_t i = 1; i < np; i++) {
            lo = fmin(lo, x[3 * i + j]);
            hi = fmax(hi, x[3 * i + j]);
        }
        v *= hi - lo;
    }
    return v;
}

/* Grids are maximally degenerate (8 cospherical points per cell, coplanar
 * hull faces): any Delaunay triangulation is acceptable, so the checkers
 * (non-strict empty spheres) judge, and the hull volume is the box's. */
static void test_grid(void)
{
    static const int64_t sizes[] = {8, 27, 125, 1000, 4096};
    char msg[CHK_MSG] = "";
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        int32_t np = 0;
        double *x = gen(DL_GEN_GRID, sizes[i], 1, &np), sum = 0;
        dl_mesh m;
        memset(&m, 0, sizeof m);
        if (x != NULL && delaunay(x, np, &m, "grid")) {
            long bad = chk_delaunay(&m, CHK_HULL, msg);
            CHECK(bad == 0, "grid %d: %ld violations: %s", (int)np, bad, msg);
            chk_volume(&m, &sum, NULL, NULL);
            double want = bbox_volume(x, np);
            CHECK(fabs(sum - want) <= 1e-12 * want, "grid %d: volume %.17g, "
                  "box %.17g", (int)np, sum, want);
            check_quality(&m, "grid");
        }
        dl_mesh_free(&m);
        free(x);
    }
}

/* Ties are broken by the points' coordinates (symbolic perturbation in
 * lexicographic order), so relabelling a degenerate set must give the
 * same triangulation up to the relabelling. */
static void test_grid_relabelled(void)
{
    int32_t np = 0;
    double *x = gen(DL_GEN_GRID, 216, 1, &np);
    if (x == NULL)
        return;
    double *y = malloc(3 * sizeof *y * np);
    int32_t *perm = malloc(sizeof *perm * np);
    for (int32_t i = 0; i < np; i++)
        perm[i] = i;
    uint64_t s = 99;
    for (int32_t i = np - 1; i > 0; i--) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        int32_t j = (int32_t)((s >> 33) % (uint64_t)(i + 1)), t = perm[i];
        perm[i] = perm[j];
        perm[j] = t;
    }
    for (int32_t i = 0; i < np; i++)
        memcpy(y + 3 * i, x + 3 * perm[i], 3 * sizeof *y);
    dl_mesh a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    if (delaunay(x, np, &a, "grid") && delaunay(y, np, &b, "grid perm")) {
        char msg[CHK_MSG] = "";
        for (int32_t i = 0; i < 4 * b.nt; i++)
            b.tet[i] = perm[b.tet[i]];
        long d = chk_compare_tets(a.tet, NULL, a.nt, b.tet, NULL, b.nt,
                                  NULL, NULL, msg);
        CHECK(d == 0, "relabelled grid: %ld tets differ: %s", d, msg);
    }
    dl_mesh_free(&a);
    dl_mesh_free(&b);
    free(perm);
    free(y);
    free(x);
}

/* Many coplanar points on every hull face, and the cube's corners: the hull
 * is the unit cube (volume 1) with flat, non-triangular facets. */
static void test_flat_hull(void)
{
    int32_t np = 1200, nsurf = 600;
    double *x = gen(DL_GEN_UNIFORM, np, 5, &np), sum = 0;
    char msg[CHK_MSG] = "";
    if (x == NULL)
        return;
    for (int c = 0; c < 8; c++)
        for (int j = 0; j < 3; j++)
            x[3 * c + j] = (c >> j) & 1;
    for (int32_t i = 8; i < nsurf; i++) {
        int axis = i % 3;
        x[3 * i + axis] = (i / 3) % 2; /* onto face x_axis = 0 or 1 */
    }
    dl_mesh m;
    memset(&m, 0, sizeof m);
    if (delaunay(x, np, &m, "flat hull")) {
        long bad = chk_delaunay(&m, CHK_HULL, msg);
        CHECK(bad == 0, "flat hull: %ld violations: %s", bad, msg);
        chk_volume(&m, &sum, NULL, NULL);
        CHECK(fabs(sum - 1.0) < 1e-12, "flat hull: volume %.17g", sum);
    }
    dl_mesh_free(&m);
    free(x);
}

static void test_deterministic(void)
{
    int32_t np = 0;
    double *x = gen(DL_GEN_POISSON, 3000, 4, &np);
    dl_mesh a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    if (x != NULL && delaunay(x, np, &a, "det a")
        && delaunay(x, np, &b, "det b"))
        CHECK(a.nt == b.nt && memcmp(a.tet, b.tet, 4 * sizeof *a.tet * a.nt)
              == 0, "two runs on the same points differ");
    dl_mesh_free(&a);
    dl_mesh_free(&b);
    free(x);
}

/* Refused inputs: an error code, a message, and an empty output. */
/* what: the case; needle: a word the message must contain (the reason). */
static void expect_refused(const double *x, int32_t np, int periodic,
                           int code, const char *what, const char *needle)
{
    dl_mesh m;
    dl_err e = {0, ""};
    memset(&m, 0x5a, sizeof m);
    int rc = dl_delaunay(x, np, periodic, UNIT, &m, &e);
    CHECK(rc == code, "%s: code %d, want %d (%s)", what, rc, code, e.msg);
    CHECK(e.code == rc && e.msg[0] != '\0', "%s: no message", what);
    CHECK(strstr(e.msg, needle) != NULL, "%s: message \"%s\" lacks \"%s\"",
          what, e.msg, needle);
    CHECK(m.tet == NULL && m.xyz == NULL && m.nt == 0, "%s: output not "
          "zeroed", what);
    if (rc == DL_OK)
        dl_mesh_free(&m);
}

static void test_bad_input(void)
{
    double x[3 * 40];
    for (int i = 0; i < 40; i++)
        for (int j = 0; j < 3; j++)
            x[3 * i + j] = 0.05 + 0.9 * (double)((i * 7 + j * 13) % 40)
                         / 40.0 + 0.001 * j * i / 40.0;
    expect_refused(x, 3, 0, DL_EINPUT, "3 points", "4");
    expect_refused(x, 0, 0, DL_EINPUT, "no points", "0");
    double y[3 * 40];
    memcpy(y, x, sizeof y);
    y[3 * 12 + 1] = NAN;
    expect_refused(y, 40, 0, DL_EINPUT, "NaN", "points[12][1]");
    memcpy(y, x, sizeof y);
    y[3 * 30 + 2] = INFINITY;
    expect_refused(y, 40, 0, DL_EINPUT, "infinity", "points[30][2]");
    memcpy(y, x, sizeof y);
    memcpy(y + 3 * 17, y + 3 * 4, 3 * sizeof *y);
    expect_refused(y, 40, 0, DL_EGEOM, "duplicate", "points[4]");
    memcpy(y, x, sizeof y);
    for (int i = 0; i < 40; i++)
        y[3 * i + 2] = 0.5;
    expect_refused(y, 40, 0, DL_EGEOM, "coplanar", "coplanar");
    for (int i = 0; i < 40; i++)
        y[3 * i + 1] = 0.75; /* and on one line (exactly: no rounding) */
    expect_refused(y, 40, 0, DL_EGEOM, "collinear", "collinear");
    memcpy(y, x, sizeof y);
    y[3 * 8] = 1.0;
    expect_refused(y, 40, 1, DL_EINPUT, "periodic x = 1", "points[8][0]");
}

int main(void)
{
    test_families();
    test_grid();
    test_grid_relabelled();
    test_flat_hull();
    test_deterministic();
    test_bad_input();
    TEST_REPORT("test_delaunay");
}
