/* test_periodic.c: dl_delaunay on periodic sets (S0 + Z^3 scaled by a
 * box), judged by the oracles: every face shared by exactly two tets up to
 * translation, each periodic tet once and in its canonical copy, offsets
 * in -1..1, volumes summing to the cell volume, empty circumspheres among
 * all translated copies, and the same set of tets as the reference built
 * from TetGen on copies of the points. Too-sparse sets must be refused. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "clean.h"
#include "delaunay.h"
#include "gen.h"
#include "order.h"
#include "space.h"
#include "testhelp.h"
#include "../oracle/check.h"
#include "../oracle/tetgen_bridge.h"

static const double UNIT[3] = {1, 1, 1};

static double *gen(dl_gen_kind kind, int64_t n, uint64_t seed, int32_t *np)
{
    double *x = NULL;
    dl_err e = {0, ""};
    int rc = dl_gen_points(kind, n, 0.3, 1, seed, &x, np, &e);
    CHECK(rc == DL_OK && x != NULL, "gen kind %d n %lld: %s", (int)kind,
          (long long)n, e.msg);
    return rc == DL_OK ? x : NULL;
}

static int periodic_delaunay(const double *x, int32_t np, const double *box,
                             dl_mesh *m, const char *label)
{
    dl_err e = {0, ""};
    memset(m, 0, sizeof *m);
    int rc = dl_delaunay(x, np, 1, box, m, &e);
    CHECK(rc == DL_OK, "%s: dl_delaunay: %d %s", label, rc, e.msg);
    if (rc != DL_OK)
        return 0;
    dl_err ve = {0, ""};
    CHECK(dl_mesh_validate(m, &ve) == DL_OK, "%s: output fails "
          "dl_mesh_validate: %s", label, ve.msg);
    CHECK(m->np == np && m->periodic == 1 && m->offset != NULL && m->nt > 0,
          "%s: output form: np %d nt %d periodic %d offsets %p", label,
          (int)m->np, (int)m->nt, m->periodic, (void *)m->offset);
    CHECK(m->box[0] == box[0] && m->box[1] == box[1] && m->box[2] == box[2],
          "%s: box %g %g %g", label, m->box[0], m->box[1], m->box[2]);
    CHECK(m->xyz != NULL && memcmp(m->xyz, x, 3 * sizeof *x * np) == 0,
          "%s: output points differ from the input", label);
    return m->np == np && m->offset != NULL && m->xyz != NULL;
}

/* All oracles on one periodic set; with_ref: also the TetGen reference
 * (general position only). */
static void judge(const double *x, int32_t np, const double *box,
                  int with_ref, const char *label)
{
    char msg[CHK_MSG] = "";
    dl_mesh m;
    if (!periodic_delaunay(x, np, box, &m, label)) {
        dl_mesh_free(&m);
        return;
    }
    long bad = chk_delaunay(&m, 0, msg);
    CHECK(bad == 0, "%s: %ld violations: %s", label, bad, msg);
    double sum = 0, want = box[0] * box[1] * box[2];
    chk_volume(&m, &sum, NULL, NULL);
    CHECK(fabs(sum - want) <= 1e-9 * want, "%s: volume %.17g, cell %.17g",
          label, sum, want);
    if (with_ref) {
        int32_t *rt = NULL, rn = 0;
        int8_t *ro = NULL;
        CHECK(tg_periodic_delaunay(x, np, box, &rt, &ro, &rn) == 0,
              "%s: TetGen reference failed", label);
        long oa = 0, ob = 0;
        bad = chk_compare_tets(m.tet, m.offset, m.nt, rt, ro, rn, &oa, &ob,
                               msg);
        CHECK(bad == 0, "%s: %ld tets only ours, %ld only TetGen's: %s",
              label, oa, ob, msg);
        free(rt);
        free(ro);
    }
    dl_quality q;
    dl_mesh_quality(&m, &q);
    double mine = chk_min_dihedral(&m, NULL);
    CHECK(q.n_tets == m.nt && fabs(q.min_dihedral.min - mine) < 1e-6,
          "%s: quality min dihedral %.17g, oracle %.17g", label,
          q.min_dihedral.min, mine);
    printf("%-26s %6d points %7d tets\n", label, (int)np, (int)m.nt);
    dl_mesh_free(&m);
}

static void test_families(void)
{
    int fast = test_fast();
    static const struct { dl_gen_kind kind; int64_t n; const char *name; }
    sets[] = {{DL_GEN_JITTERED, 512, "jittered"},
              {DL_GEN_JITTERED, 8000, "jittered"},
              {DL_GEN_POISSON, 1000, "poisson"},
              {DL_GEN_POISSON, 10000, "poisson"},
              {DL_GEN_UNIFORM, 4000, "uniform"}};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++) {
        int64_t n = fast && sets[i].n > 2000 ? 2000 : sets[i].n;
        int32_t np = 0;
        char label[64];
        double *x = gen(sets[i].kind, n, 77 + i, &np);
        snprintf(label, sizeof label, "periodic %s %lld", sets[i].name,
                 (long long)n);
        if (x != NULL)
            judge(x, np, UNIT, 1, label);
        free(x);
    }
}

/* A non-cubic cell: the unit-cube set stretched to box (2, 1, 0.5). */
static void test_box(void)
{
    static const double box[3] = {2.0, 1.0, 0.5};
    int32_t np = 0;
    double *x = gen(DL_GEN_JITTERED, 3375, 5, &np);
    if (x == NULL)
        return;
    for (int32_t i = 0; i < np; i++)
        for (int j = 0; j < 3; j++)
            x[3 * i + j] *= box[j];
    judge(x, np, box, 1, "periodic box 2x1x0.5");
    free(x);
}

/* The periodic grid: every cell's 8 corners cospherical, no unique
 * Delaunay; only the checkers judge. */
static void test_grid(void)
{
    int32_t np = 0;
    double *x = gen(DL_GEN_GRID, 512, 1, &np);
    if (x != NULL)
        judge(x, np, UNIT, 0, "periodic grid 512");
    free(x);
}

/* Points on the cell's faces (coordinate exactly 0) and just below 1. */
static void test_cell_faces(void)
{
    int32_t np = 0;
    double *x = gen(DL_GEN_JITTERED, 1000, 9, &np);
    if (x == NULL)
        return;
    x[0] = 0.0;
    x[3 * 1 + 1] = 0.0;
    x[3 * 2 + 2] = 0.0;
    x[3 * 3] = nextafter(1.0, 0.0);
    x[3 * 4 + 1] = nextafter(1.0, 0.0);
    judge(x, np, UNIT, 1, "periodic on cell faces");
    free(x);
}

/* Too sparse for a simplicial complex on the torus: refused. Borderline
 * sizes: refused with DL_EGEOM, or accepted and then fully correct. */
static void test_sparse(void)
{
    static const int64_t sizes[] = {5, 8, 27, 40, 64, 125};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        int32_t np = 0;
        dl_gen_kind kind = sizes[i] == 5 || sizes[i] == 40 ? DL_GEN_UNIFORM
                                                           : DL_GEN_JITTERED;
        double *x = gen(kind, sizes[i], 3, &np);
        if (x == NULL)
            continue;
        dl_mesh m;
        dl_err e = {0, ""};
        memset(&m, 0, sizeof m);
        int rc = dl_delaunay(x, np, 1, UNIT, &m, &e);
        char label[64];
        snprintf(label, sizeof label, "sparse %d", (int)np);
        if (np <= 8) {
            CHECK(rc == DL_EGEOM && e.msg[0] != '\0', "%s: code %d, want "
                  "DL_EGEOM with a message (%s)", label, rc, e.msg);
            CHECK(m.tet == NULL && m.nt == 0, "%s: output not zeroed",
                  label);
        } else {
            CHECK(rc == DL_OK || rc == DL_EGEOM, "%s: code %d (%s)", label,
                  rc, e.msg);
            printf("%s: %s\n", label, rc == DL_OK ? "accepted" : e.msg);
            if (rc == DL_OK)
                judge(x, np, UNIT, 1, label);
        }
        dl_mesh_free(&m);
        free(x);
    }
}

/* A set dense but for one void, too wide for the torus, over many chunks
 * of slots: the margin check on several threads names the same tet (its
 * radius) as on one, and refuses it. */
static void test_sparse_threads(void)
{
    int32_t np = 0, kept = 0;
    double *x = gen(DL_GEN_JITTERED, 20000, 9, &np);
    for (int32_t i = 0; x != NULL && i < np; i++) {
        const double *p = x + 3 * (size_t)i;
        double d2 = (p[0] - 0.5) * (p[0] - 0.5) + (p[1] - 0.5) * (p[1] - 0.5)
                  + (p[2] - 0.5) * (p[2] - 0.5);
        if (d2 > 0.3 * 0.3)
            memmove(x + 3 * (size_t)kept++, p, 3 * sizeof *p);
    }
    char first[DL_ERR_MSG] = "";
    for (int threads = 1; x != NULL && threads <= 3; threads++) {
        dl_space sp;
        dl_err e = {0, ""};
        int rc = dl_space_build(&sp, x, kept, 1, UNIT, 1, threads, &e);
        CHECK(rc == DL_EGEOM && strstr(e.msg, "too sparse") != NULL,
              "void of radius 0.3, %d threads: code %d (%s)", threads, rc,
              e.msg);
        if (threads == 1)
            snprintf(first, sizeof first, "%s", e.msg);
        else
            CHECK(strcmp(first, e.msg) == 0, "void, %d threads: \"%s\", "
                  "1 thread: \"%s\"", threads, e.msg, first);
        dl_space_free(&sp);
    }
    free(x);
}

/* Do spaces a and b hold the same vertices and tets, slot for slot? */
static int same_space(const dl_space *a, const dl_space *b)
{
    const dl_tri *ta = a->tri, *tb = b->tri;
    int32_t ns = dl_tri_nslots(ta);
    return a->nv == b->nv && ns == dl_tri_nslots(tb) &&
           memcmp(a->orig, b->orig, (size_t)a->nv * sizeof *a->orig) == 0 &&
           memcmp(dl_tri_xyz(ta), dl_tri_xyz(tb),
                  (size_t)a->nv * 3 * sizeof(double)) == 0 &&
           memcmp(dl_tri_tets(ta), dl_tri_tets(tb),
                  (size_t)ns * 4 * sizeof(int32_t)) == 0 &&
           memcmp(dl_tri_nbrs(ta), dl_tri_nbrs(tb),
                  (size_t)ns * 4 * sizeof(int32_t)) == 0;
}

/* dl_space_rebuild, into the arrays of a triangulation of other points,
 * gives what a fresh dl_space_build gives, slot for slot: periodic and
 * bounded, with enough points (80k) for the build's rounds on two
 * threads. */
static void test_rebuild(void)
{
    for (int periodic = 1; periodic >= 0; periodic--) {
        int32_t np = 0;
        double *x = NULL, *y = NULL;
        dl_err e = {0, ""};
        if (dl_gen_points(DL_GEN_JITTERED, 80000, 0.3, periodic, 3, &x, &np,
                          &e) != DL_OK ||
            (y = malloc((size_t)np * 3 * sizeof *y)) == NULL) {
            CHECK(0, "gen: %s", e.msg);
            free(x);
            return;
        }
        uint64_t st = 17; /* y: x moved by up to a tenth of a spacing */
        for (int32_t i = 0; i < 3 * np; i++) {
            double u = (double)(dl_order_rand(&st) >> 11) * 0x1.0p-53;
            y[i] = x[i] + (u - 0.5) * 0.2 / 43.0;
            if (periodic)
                y[i] = y[i] < 0 ? y[i] + 1 : y[i] >= 1 ? y[i] - 1 : y[i];
        }
        dl_space a, b;
        int ra = dl_space_build(&a, x, np, periodic, UNIT, 1, 2, &e);
        int rb = dl_space_build(&b, y, np, periodic, UNIT, 5, 2, &e);
        CHECK(ra == DL_OK && rb == DL_OK, "builds: %s", e.msg);
        if (ra == DL_OK && rb == DL_OK) {
            int rc = dl_space_rebuild(&a, y, 5, &e);
            CHECK(rc == DL_OK, "rebuild: %s", e.msg);
            CHECK(rc == DL_OK && same_space(&a, &b),
                  "%s: the rebuild differs from a fresh build",
                  periodic ? "periodic" : "bounded");
        }
        dl_space_free(&a);
        dl_space_free(&b);
        free(x);
        free(y);
    }
}

static void test_deterministic(void)
{
    int32_t np = 0;
    double *x = gen(DL_GEN_POISSON, 2000, 4, &np);
    dl_mesh a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    if (x != NULL && periodic_delaunay(x, np, UNIT, &a, "det a")
        && periodic_delaunay(x, np, UNIT, &b, "det b"))
        CHECK(a.nt == b.nt
              && memcmp(a.tet, b.tet, 4 * sizeof *a.tet * a.nt) == 0
              && memcmp(a.offset, b.offset, 12 * (size_t)a.nt) == 0,
              "two runs on the same points differ");
    dl_mesh_free(&a);
    dl_mesh_free(&b);
    free(x);
}

static void test_bad_input(void)
{
    int32_t np = 0;
    double *x = gen(DL_GEN_JITTERED, 1000, 2, &np);
    static const struct { int j; double v; const char *what; } bad[] = {
        {0, 1.0, "x = 1 (outside [0,1))"}, {1, -1e-9, "y < 0"},
        {2, 7.0, "z = 7"}, {0, NAN, "NaN"}};
    for (size_t i = 0; x != NULL && i < sizeof bad / sizeof bad[0]; i++) {
        dl_mesh m;
        dl_err e = {0, ""};
        double keep = x[3 * 17 + bad[i].j];
        x[3 * 17 + bad[i].j] = bad[i].v;
        int rc = dl_delaunay(x, np, 1, UNIT, &m, &e);
        CHECK(rc == DL_EINPUT && e.msg[0] != '\0', "periodic %s: code %d, "
              "want DL_EINPUT (%s)", bad[i].what, rc, e.msg);
        if (rc == DL_OK)
            dl_mesh_free(&m);
        x[3 * 17 + bad[i].j] = keep;
    }
    free(x);
}

int main(void)
{
    test_families();
    test_box();
    test_grid();
    test_cell_faces();
    test_sparse();
    test_sparse_threads();
    test_deterministic();
    test_rebuild();
    test_bad_input();
    TEST_REPORT("test_periodic");
}
