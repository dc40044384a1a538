/* test_pass.c: the pass's colour classes and its tori. The pass places a
 * class's points in parallel, and its result may not depend on the thread
 * count: that holds only if no two points of a class share a tet or a
 * neighbour. The oracle is the greedy colouring in index order of that
 * graph, built here from the tets' edges (not from stars), for bounded and
 * periodic sets. The circles of torus.h, which the pass and the repair
 * rank candidates by, are checked against what defines them: a centre
 * equidistant from the corners in their plane, and distances to points
 * placed at known distances from the circle. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "engine_internal.h"
#include "torus.h"
#include "testhelp.h"

static uint64_t rng = 0x9e3779b97f4a7c15ull;

static double urand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) * 0x1p-53;
}

/* Point-to-point adjacency of the original points, from the edges of the
 * live finite tets with an end at an original vertex (periodic: the tets
 * among copies only at the layer's outer rim are no tets of the torus):
 * adj[p * cap ..] holds deg[p] neighbours. */
static int edges_of(const dl_space *s, int32_t n, int cap, int32_t *adj,
                    int32_t *deg)
{
    const int32_t *tv = dl_tri_tets(s->tri);
    memset(deg, 0, (size_t)n * sizeof *deg);
    for (int32_t t = 0; t < dl_tri_nslots(s->tri); t++) {
        const int32_t *v = tv + 4 * (size_t)t;
        if (v[0] == DL_DEAD)
            continue;
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < 4; b++) {
                if (a == b || v[a] < 0 || v[b] < 0 ||
                    (v[a] >= n && v[b] >= n))
                    continue;
                int32_t p = s->orig[v[a]], q = s->orig[v[b]], k;
                if (p == q)
                    continue;
                for (k = 0; k < deg[p] && adj[p * cap + k] != q; k++)
                    ;
                if (k == deg[p]) {
                    if (deg[p] == cap)
                        return 0;
                    adj[p * cap + deg[p]++] = q;
                }
            }
    }
    return 1;
}

static void check_colours(const char *name, const double *xyz, int32_t n,
                          int periodic)
{
    enum { CAP = 96 };
    dl_options opt;
    memset(&opt, 0, sizeof opt);
    dl_engine e;
    memset(&e, 0, sizeof e);
    dl_err err = {0};
    const double box[3] = {1, 1, 1};
    e.opt = &opt;
    e.n = n;
    e.threads = 2;
    int rc = dl_space_build(&e.sp, xyz, n, periodic, box, 1, 2, &err);
    CHECK(rc == DL_OK, "%s: build: %s", name, err.msg);
    if (rc != DL_OK)
        return;
    int32_t *col = malloc((size_t)n * sizeof *col);
    int32_t *want = malloc((size_t)n * sizeof *want);
    int32_t *adj = malloc((size_t)n * CAP * sizeof *adj);
    int32_t *deg = malloc((size_t)n * sizeof *deg);
    int32_t ncol = 0;
    CHECK(dl_pass_colour(&e, NULL, col, &ncol) == DL_OK, "%s: colour", name);
    CHECK(edges_of(&e.sp, n, CAP, adj, deg), "%s: degree over %d", name, CAP);
    /* greedy in index order, colours marked by the lower neighbours within
     * two edges */
    int32_t nwant = 0, clash = 0, wrong = 0;
    uint8_t used[4096];
    for (int32_t p = 0; p < n; p++) {
        memset(used, 0, sizeof used);
        for (int32_t a = 0; a < deg[p]; a++) {
            int32_t q = adj[p * CAP + a];
            if (q < p)
                used[want[q]] = 1;
            for (int32_t b = 0; b < deg[q]; b++) {
                int32_t r = adj[q * CAP + b];
                if (r < p)
                    used[want[r]] = 1;
                if (r != p && col[r] == col[p])
                    clash++;
            }
            if (col[q] == col[p])
                clash++;
        }
        int32_t c = 0;
        while (used[c])
            c++;
        want[p] = c;
        if (c + 1 > nwant)
            nwant = c + 1;
        wrong += col[p] != c;
    }
    CHECK(clash == 0, "%s: %d pairs within two edges share a class", name,
          (int)clash);
    CHECK(wrong == 0 && ncol == nwant, "%s: %d points off the greedy "
          "colouring; %d classes, the greedy one has %d", name, (int)wrong,
          (int)ncol, (int)nwant);
    printf("  %-28s %6d points, %3d classes\n", name, (int)n, (int)ncol);
    free(col);
    free(want);
    free(adj);
    free(deg);
    dl_space_free(&e.sp);
}


static double dist(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* x = c + s u + h n: s along the in-plane unit vector u, h along n. */
static void at(const dl_circle *k, const double *u, double s, double h,
               double x[3])
{
    for (int j = 0; j < 3; j++)
        x[j] = k->c[j] + s * u[j] + h * k->n[j];
}

/* Random triangles at random scales: the circle through their corners,
 * and the clearance of points at known distances from it. */
static void check_circles(void)
{
    int bad_def = 0, bad_perm = 0, bad_clear = 0, bad_reach = 0;
    for (int trial = 0; trial < 2000; trial++) {
        double scale = pow(10.0, 6 * urand() - 3), p[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                p[i][j] = scale * (urand() - 0.5) + 5 * scale;
        dl_circle k, kp;
        if (!dl_circle_of(p[0], p[1], p[2], &k)) {
            bad_def++;
            continue;
        }
        double tol = 1e-9 * k.r;
        double nn = sqrt(k.n[0] * k.n[0] + k.n[1] * k.n[1] + k.n[2] * k.n[2]);
        for (int i = 0; i < 3; i++) {
            double d[3] = {p[i][0] - k.c[0], p[i][1] - k.c[1],
                           p[i][2] - k.c[2]};
            if (fabs(dist(p[i], k.c) - k.r) > tol ||
                fabs(d[0] * k.n[0] + d[1] * k.n[1] + d[2] * k.n[2]) > tol)
                bad_def++;
            if (!(dl_circle_clearance(&k, p[i]) < 1e-6))
                bad_clear++; /* the corners lie on the circle */
        }
        if (fabs(nn - 1) > 1e-12)
            bad_def++;
        if (!dl_circle_of(p[2], p[0], p[1], &kp) ||
            fabs(kp.r - k.r) > tol || dist(kp.c, k.c) > tol)
            bad_perm++;
        /* u: in the plane, towards corner 0 */
        double u[3];
        for (int j = 0; j < 3; j++)
            u[j] = (p[0][j] - k.c[j]) / k.r;
        double h = (urand() * 2 - 1) * k.r, s = urand() * 3 * k.r, x[3];
        at(&k, u, s, h, x);
        double want = sqrt(h * h + (s - k.r) * (s - k.r)) / k.r;
        if (fabs(dl_circle_clearance(&k, x) - want) > 1e-9 * (1 + want))
            bad_clear++;
        at(&k, u, 0, 0, x);
        if (fabs(dl_circle_clearance(&k, x) - 1) > 1e-9)
            bad_clear++; /* the centre: one radius from every point */
        /* a ball around a point d beyond the circle, in its plane */
        double d = urand() * k.r, reach = urand() * k.r;
        at(&k, u, k.r + d, 0, x);
        double gap = d - (DL_TORUS_TAU * k.r + reach);
        if (fabs(gap) > 1e-6 * k.r &&
            dl_circle_reaches(&k, x, reach) != (gap < 0))
            bad_reach++;
    }
    CHECK(bad_def == 0, "%d circles not through their corners", bad_def);
    CHECK(bad_perm == 0, "%d circles changed with the corners' order",
          bad_perm);
    CHECK(bad_clear == 0, "%d clearances off", bad_clear);
    CHECK(bad_reach == 0, "%d reach tests wrong", bad_reach);
    double a[3] = {0, 0, 0}, b[3] = {1, 1, 1}, c[3] = {2, 2, 2};
    dl_circle k;
    CHECK(dl_circle_of(a, b, c, &k) == 0, "collinear corners have a circle");
    CHECK(dl_circle_of(a, a, c, &k) == 0, "a doubled corner has a circle");
}

/* The least clearance over a set of circles: a full scan is the min of
 * the single clearances, the same bits in any order of the circles; with
 * a floor the scan stops at the first circle that takes it to the floor
 * or below, and names it. */
static void check_circle_sets(void)
{
    enum { NC = 40 };
    int bad_min = 0, bad_order = 0, bad_floor = 0;
    for (int trial = 0; trial < 500; trial++) {
        dl_circle c[NC], r[NC];
        int n = 0;
        while (n < NC) {
            double p[3][3];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    p[i][j] = urand();
            n += dl_circle_of(p[0], p[1], p[2], &c[n]);
        }
        double x[3] = {urand(), urand(), urand()}, want = INFINITY;
        int arg = -1;
        for (int q = 0; q < NC; q++)
            if (dl_circle_clearance(&c[q], x) < want) {
                want = dl_circle_clearance(&c[q], x);
                arg = q;
            }
        int at;
        double got = dl_circles_clearance(c, NC, x, -INFINITY, &at);
        if (got != want || at != arg)
            bad_min++;
        for (int q = 0; q < NC; q++)
            r[q] = c[(q * 7 + trial) % NC]; /* 7 is prime to NC */
        if (dl_circles_clearance(r, NC, x, -INFINITY, &at) != want)
            bad_order++;
        /* a floor between the min and the first circle's clearance */
        double first = dl_circle_clearance(&c[0], x);
        double floor = want + urand() * (first - want);
        got = dl_circles_clearance(c, NC, x, floor, &at);
        int stop = 0;
        while (dl_circle_clearance(&c[stop], x) > floor)
            stop++;
        if (first > floor
                ? !(got <= floor && at == stop &&
                    got == dl_circle_clearance(&c[stop], x))
                : !(got == first && at == 0))
            bad_floor++;
    }
    CHECK(bad_min == 0, "%d full scans not the least clearance", bad_min);
    CHECK(bad_order == 0, "%d full scans changed with the circles' order",
          bad_order);
    CHECK(bad_floor == 0, "%d scans with a floor stopped wrong", bad_floor);
}

int main(void)
{
    check_circles();
    check_circle_sets();
    int32_t n = test_fast() ? 2000 : 6000;
    double *xyz = malloc((size_t)n * 3 * sizeof *xyz);
    for (int32_t i = 0; i < 3 * n; i++)
        xyz[i] = urand();
    check_colours("uniform cube", xyz, n, 0);
    check_colours("uniform periodic", xyz, n, 1);
    /* a jittered grid: many near-cospherical neighbourhoods */
    int32_t m = 16, k = 0;
    for (int32_t a = 0; a < m; a++)
        for (int32_t b = 0; b < m; b++)
            for (int32_t c = 0; c < m; c++, k++) {
                xyz[3 * k] = (a + 0.5 + 0.3 * (urand() - 0.5)) / m;
                xyz[3 * k + 1] = (b + 0.5 + 0.3 * (urand() - 0.5)) / m;
                xyz[3 * k + 2] = (c + 0.5 + 0.3 * (urand() - 0.5)) / m;
            }
    check_colours("jittered periodic", xyz, k, 1);
    free(xyz);
    TEST_REPORT("test_pass");
}
