/* test_kernel.c: the dynamic Delaunay triangulation (core/delaunay.c).
 * Oracles: the invariant checker with local Delaunay of every face, and
 * uniqueness: with symbolic perturbation the Delaunay triangulation of a
 * point set is unique, so after any sequence of moves the tets must be
 * exactly those of a fresh build of the final points. Rollback must restore
 * the previous state slot for slot. A probe must change nothing, and when it
 * claims to be exact it must name exactly what the insertion then does. A
 * change replayed on a clone must give the clone the same tets. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "delaunay.h"
#include "order.h"
#include "testhelp.h"

static double urand(uint64_t *s)
{
    return (double)(dl_order_rand(s) >> 11) * 0x1.0p-53;
}

typedef struct quad {
    int32_t v[4];
} quad;

static int cmp_quad(const void *a, const void *b)
{
    return memcmp(a, b, sizeof(quad));
}

/* The finite tets of t as sorted vertex quadruples (each sorted too). */
static quad *tet_set(const dl_tri *t, int32_t *n)
{
    const int32_t *tv = dl_tri_tets(t);
    int32_t ns = dl_tri_nslots(t), k = 0;
    quad *q = malloc((size_t)(ns + 1) * sizeof *q);
    for (int32_t s = 0; s < ns; s++) {
        const int32_t *v = tv + 4 * (size_t)s;
        if (v[0] == DL_DEAD || v[0] < 0 || v[1] < 0 || v[2] < 0 || v[3] < 0)
            continue;
        quad x;
        memcpy(x.v, v, sizeof x.v);
        for (int i = 0; i < 4; i++)
            for (int j = i + 1; j < 4; j++)
                if (x.v[j] < x.v[i]) {
                    int32_t y = x.v[i]; x.v[i] = x.v[j]; x.v[j] = y;
                }
        q[k++] = x;
    }
    qsort(q, (size_t)k, sizeof *q, cmp_quad);
    *n = k;
    return q;
}

static int same_tets(const dl_tri *a, const dl_tri *b)
{
    int32_t na, nb;
    quad *qa = tet_set(a, &na), *qb = tet_set(b, &nb);
    int same = na == nb && memcmp(qa, qb, (size_t)na * sizeof *qa) == 0;
    free(qa);
    free(qb);
    return same;
}

static double *random_points(int32_t n, uint64_t seed, int grid)
{
    double *p = malloc((size_t)n * 3 * sizeof *p);
    uint64_t s = seed;
    int k = (int)ceil(cbrt((double)n));
    for (int32_t i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) {
            if (grid) {
                int c = j == 0 ? i % k : j == 1 ? i / k % k : i / (k * k);
                p[3 * i + j] = c;
            } else {
                p[3 * i + j] = urand(&s);
            }
        }
    return p;
}

static void test_build(int32_t n, int grid)
{
    double *p = random_points(n, 42 + (uint64_t)n, grid);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    int rc = dl_tri_build(t, p, n, 7, 1, &err);
    CHECK(rc == DL_OK, "build n=%d grid=%d: %s", (int)n, grid, err.msg);
    rc = dl_tri_check(t, 1, &err);
    CHECK(rc == DL_OK, "check n=%d grid=%d: %s", (int)n, grid, err.msg);
    /* another insertion order gives the same triangulation */
    dl_tri *u = dl_tri_new(&err);
    rc = dl_tri_build(u, p, n, 99, 1, &err);
    CHECK(rc == DL_OK && same_tets(t, u),
          "seed independence n=%d grid=%d", (int)n, grid);
    dl_tri_free(t);
    dl_tri_free(u);
    free(p);
}

/* Snapshot of the live state, to compare before/after a rollback. */
static size_t snapshot(const dl_tri *t, int32_t **out)
{
    int32_t ns = dl_tri_nslots(t);
    size_t n = 8 * (size_t)ns;
    int32_t *s = malloc(n * sizeof *s + 1);
    for (int32_t i = 0; i < ns; i++) {
        memcpy(s + 8 * (size_t)i, dl_tri_tets(t) + 4 * (size_t)i, 16);
        if (s[8 * (size_t)i] == DL_DEAD)
            memset(s + 8 * (size_t)i + 1, 0, 28);
        else
            memcpy(s + 8 * (size_t)i + 4, dl_tri_nbrs(t) + 4 * (size_t)i, 16);
    }
    *out = s;
    return n;
}

/* Builds of 2^16 points and more insert their last rounds in two regions
 * at once: one thread or two must give the same slots, and the result must
 * be the Delaunay triangulation (the checker), the same as from another
 * insertion order (uniqueness). A grid is the degenerate case (every cell
 * cospherical), where only the symbolic perturbation makes it unique. */
static void test_build_regions(int32_t n, int grid)
{
    double *p = random_points(n, 5 + (uint64_t)n, grid);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err), *u = dl_tri_new(&err),
           *v = dl_tri_new(&err);
    CHECK(dl_tri_build(t, p, n, 7, 1, &err) == DL_OK, "build n=%d grid=%d, "
          "1 thread: %s", (int)n, grid, err.msg);
    CHECK(dl_tri_build(u, p, n, 7, 2, &err) == DL_OK, "build n=%d grid=%d, "
          "2 threads: %s", (int)n, grid, err.msg);
    int32_t *a = NULL, *b = NULL;
    size_t na = snapshot(t, &a), nb = snapshot(u, &b);
    CHECK(na == nb && memcmp(a, b, na * sizeof *a) == 0, "n=%d grid=%d: 1 "
          "and 2 threads give other slots", (int)n, grid);
    CHECK(dl_tri_check(u, 1, &err) == DL_OK, "check n=%d grid=%d: %s",
          (int)n, grid, err.msg);
    CHECK(dl_tri_build(v, p, n, 99, 2, &err) == DL_OK && same_tets(u, v),
          "seed independence n=%d grid=%d", (int)n, grid);
    /* the slots come renumbered by least finite vertex, none dead */
    int32_t ns = dl_tri_nslots(u), dead = 0, unordered = 0, prev = -1;
    for (int32_t s = 0; s < ns; s++) {
        const int32_t *tv = dl_tri_tets(u) + 4 * (size_t)s;
        int32_t lo = INT32_MAX;
        for (int i = 0; i < 4; i++)
            lo = tv[i] >= 0 && tv[i] < lo ? tv[i] : lo;
        dead += tv[0] == DL_DEAD;
        unordered += tv[0] != DL_DEAD && lo < prev;
        prev = tv[0] != DL_DEAD ? lo : prev;
    }
    CHECK(dead == 0 && unordered == 0, "n=%d grid=%d: %d of %d slots dead, "
          "%d out of order", (int)n, grid, (int)dead, (int)ns,
          (int)unordered);
    /* a build into a used triangulation (its arrays and the spare the
     * renumbering writes into are reused) gives the same slots */
    CHECK(dl_tri_build(v, p, n, 7, 2, &err) == DL_OK, "rebuild n=%d: %s",
          (int)n, err.msg);
    int32_t *c = NULL;
    size_t nc = snapshot(v, &c);
    CHECK(nc == nb && memcmp(c, b, nc * sizeof *c) == 0, "n=%d grid=%d: a "
          "rebuild gives other slots", (int)n, grid);
    free(c);
    free(a);
    free(b);
    dl_tri_free(t);
    dl_tri_free(u);
    dl_tri_free(v);
    free(p);
}

static void test_moves(int32_t n, int grid, int nmoves)
{
    double *p = random_points(n, 1000 + (uint64_t)n, grid);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    CHECK(dl_tri_build(t, p, n, 3, 1, &err) == DL_OK, "build: %s", err.msg);
    uint64_t s = 5;
    int ok_moves = 0, rb_ok = 1, check_ok = 1;
    double h = grid ? 0.3 : 0.3 / cbrt((double)n);
    for (int m = 0; m < nmoves; m++) {
        int32_t v = (int32_t)(dl_order_rand(&s) % (uint64_t)n);
        double x[3];
        for (int j = 0; j < 3; j++)
            x[j] = p[3 * v + j] + h * (2 * urand(&s) - 1);
        int rollback = m % 3 == 0;
        int32_t *before = NULL;
        size_t nb = rollback ? snapshot(t, &before) : 0;
        dl_tri_begin(t);
        dl_err e2 = {0};
        int rc = dl_tri_move(t, v, x, &e2);
        if (rc == DL_OK && !rollback) {
            dl_tri_commit(t);
            memcpy(p + 3 * v, x, sizeof x);
            ok_moves++;
        } else {
            dl_tri_rollback(t);
        }
        if (rollback) {
            int32_t *after;
            size_t na = snapshot(t, &after);
            if (na != nb || memcmp(before, after, na * sizeof *after) != 0)
                rb_ok = 0;
            free(after);
            free(before);
        }
        if (m % 50 == 0 && dl_tri_check(t, 1, &err) != DL_OK) {
            check_ok = 0;
            break;
        }
    }
    CHECK(rb_ok, "rollback restores the state (n=%d grid=%d)", (int)n, grid);
    CHECK(check_ok, "invariants during moves: %s", err.msg);
    CHECK(dl_tri_check(t, 1, &err) == DL_OK, "after moves: %s", err.msg);
    CHECK(ok_moves > nmoves / 3, "moves succeeded: %d of %d", ok_moves,
          nmoves);
    dl_tri *u = dl_tri_new(&err);
    CHECK(dl_tri_build(u, p, n, 11, 1, &err) == DL_OK, "rebuild: %s", err.msg);
    CHECK(same_tets(t, u), "moves give the Delaunay of the final points "
          "(n=%d grid=%d)", (int)n, grid);
    dl_tri_free(u);
    dl_tri_free(t);
    free(p);
}

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

static void sort_quad(int32_t v[4])
{
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++)
            if (v[j] < v[i]) {
                int32_t y = v[i]; v[i] = v[j]; v[j] = y;
            }
}

/* What the last probe (of m points ids[k]) said, as sorted lists: the
 * destroyed slots, and the new tets as sorted quadruples. */
static int probe_lists(const dl_tri *t, int m, const int32_t *ids,
                       int32_t **dead, quad **fresh, int32_t *nfresh)
{
    const int32_t *d, *tv = dl_tri_tets(t);
    int32_t nd = dl_tri_probe_dead(t, &d), nf = 0;
    *dead = malloc((size_t)(nd + 1) * sizeof **dead);
    memcpy(*dead, d, (size_t)nd * sizeof *d);
    qsort(*dead, (size_t)nd, sizeof **dead, cmp_i32);
    for (int k = 0; k < m; k++) {
        int32_t n;
        dl_tri_probe_faces(t, k, &n);
        nf += n;
    }
    *fresh = malloc((size_t)(nf + 1) * sizeof **fresh);
    nf = 0;
    for (int k = 0; k < m; k++) {
        int32_t n;
        const int32_t *f = dl_tri_probe_faces(t, k, &n);
        for (int32_t j = 0; j < n; j++) {
            const int32_t *sv = tv + (f[j] & ~3), *fi = DL_FACE[f[j] & 3];
            quad q = {{sv[fi[0]], sv[fi[1]], sv[fi[2]], ids[k]}};
            sort_quad(q.v);
            (*fresh)[nf++] = q;
        }
    }
    qsort(*fresh, (size_t)nf, sizeof **fresh, cmp_quad);
    *nfresh = nf;
    return nd;
}

/* The same lists from the transaction log, after the real insertions:
 * kills from the kill0-th on, creations from the made0-th on. */
static int real_lists(const dl_tri *t, int32_t kill0, int32_t made0,
                      int32_t **dead, quad **fresh, int32_t *nfresh)
{
    int32_t nd = dl_tri_nkilled(t) - kill0, nf = 0;
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    *dead = malloc((size_t)(nd + 1) * sizeof **dead);
    for (int32_t k = 0; k < nd; k++)
        (*dead)[k] = dl_tri_killed_slot(t, kill0 + k);
    qsort(*dead, (size_t)nd, sizeof **dead, cmp_i32);
    *fresh = malloc((size_t)(dl_tri_ncreated(t) - made0 + 1) *
                    sizeof **fresh);
    for (int32_t k = made0; k < dl_tri_ncreated(t); k++) {
        const int32_t *v = tv + 4 * (size_t)c[k];
        if (v[0] == DL_DEAD)
            continue;
        quad q;
        memcpy(q.v, v, sizeof q.v);
        sort_quad(q.v);
        (*fresh)[nf++] = q;
    }
    qsort(*fresh, (size_t)nf, sizeof **fresh, cmp_quad);
    *nfresh = nf;
    return nd;
}

/* Remove one vertex (or two: m = 2, the second a near or a far one), then
 * probe positions for them and compare with inserting them for real. */
static void test_probe(int32_t n, int grid, int ntries, int min_exact)
{
    double *p = random_points(n, 77 + (uint64_t)n, grid);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    CHECK(dl_tri_build(t, p, n, 3, 1, &err) == DL_OK, "build: %s", err.msg);
    uint64_t s = 9;
    int exact = 0, unsure = 0, same = 1, still = 1, kept = 0;
    double h = grid ? 0.3 : 0.3 / cbrt((double)n);
    for (int a = 0; a < ntries; a++) {
        int m = 1 + a % 2;
        int32_t ids[2], hint[2];
        ids[0] = (int32_t)(dl_order_rand(&s) % (uint64_t)n);
        ids[1] = (ids[0] + (a % 4 == 1 ? 1 : n / 2)) % n; /* near or far */
        dl_tri_begin(t);
        int rc = DL_OK;
        for (int k = 0; k < m && rc == DL_OK; k++)
            rc = dl_tri_remove(t, ids[k], &hint[k], NULL);
        if (rc != DL_OK) {
            dl_tri_rollback(t);
            continue;
        }
        dl_tri_mark(t);
        double x[6];
        for (int k = 0; k < m; k++)
            for (int j = 0; j < 3; j++)
                x[3 * k + j] = p[3 * ids[k] + j] + h * (2 * urand(&s) - 1);
        int32_t *before, *after;
        size_t nb = snapshot(t, &before);
        int pr = dl_tri_probe(t, m, x, hint);
        size_t na = snapshot(t, &after);
        still &= na == nb && memcmp(before, after, na * sizeof *after) == 0;
        free(before);
        free(after);
        int32_t *pd = NULL, *rd = NULL, npf = 0, nrf = 0, npd = 0, nrd;
        quad *pf = NULL, *rf = NULL;
        if (pr == 1)
            npd = probe_lists(t, m, ids, &pd, &pf, &npf);
        int32_t kill0 = dl_tri_nkilled(t), made0 = dl_tri_ncreated(t);
        rc = DL_OK;
        for (int k = 0; k < m && rc == DL_OK; k++)
            rc = dl_tri_insert(t, ids[k], x + 3 * k, hint[k], NULL);
        if (pr == 1 && rc == DL_OK) {
            exact++;
            nrd = real_lists(t, kill0, made0, &rd, &rf, &nrf);
            same &= npd == nrd && npf == nrf &&
                    memcmp(pd, rd, (size_t)npd * sizeof *pd) == 0 &&
                    memcmp(pf, rf, (size_t)npf * sizeof *pf) == 0;
        } else if (pr == 0) {
            unsure++;
        }
        free(pd);
        free(rd);
        free(pf);
        free(rf);
        /* every third move is kept, so that later probes meet tets whose
         * points have moved since the probes' cache saw their slots */
        if (a % 3 == 2 && rc == DL_OK) {
            dl_tri_commit(t);
            kept++;
        } else {
            dl_tri_rollback(t);
        }
    }
    CHECK(kept > ntries / 6, "probes: %d moves kept of %d", kept, ntries);
    CHECK(still, "probes change nothing (n=%d grid=%d)", (int)n, grid);
    CHECK(same, "exact probes name what the insertion does (n=%d grid=%d, "
          "%d exact)", (int)n, grid, exact);
    CHECK(exact >= min_exact && unsure > 0, "probes: %d exact, %d unsure "
          "of %d (n=%d grid=%d)", exact, unsure, ntries, (int)n, grid);
    CHECK(dl_tri_check(t, 1, &err) == DL_OK, "after probes: %s", err.msg);
    dl_tri_free(t);
    free(p);
}

/* The net change of the open transaction: the tets it killed that existed
 * before it (vertices sorted) and those it made that live (in slot order),
 * as dl_tri_replace takes them; returns the number killed, *nc made. */
static int32_t net_change(const dl_tri *t, int32_t **kill, int32_t **make,
                          int32_t *nc)
{
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    int32_t nk = 0;
    *kill = malloc(4 * (size_t)(dl_tri_nkilled(t) + dl_tri_ncreated(t) + 2) *
                   sizeof **kill);
    *make = malloc(4 * (size_t)(dl_tri_ncreated(t) + 1) * sizeof **make);
    for (int32_t k = 0; k < dl_tri_nkilled(t); k++) {
        const int32_t *v = dl_tri_killed_tet(t, k);
        if (v != NULL) {
            memcpy(*kill + 4 * (size_t)nk, v, 4 * sizeof *v);
            sort_quad(*kill + 4 * (size_t)nk++);
        }
    }
    *nc = 0;
    for (int32_t k = 0; k < dl_tri_ncreated(t); k++)
        if (tv[4 * (size_t)c[k]] != DL_DEAD)
            memcpy(*make + 4 * (size_t)(*nc)++, tv + 4 * (size_t)c[k],
                   4 * sizeof *tv);
    return nk;
}

/* The point nearest x that is no vertex of the n4 / 4 tets v, or -1. */
static int32_t nearest_other(const double *p, int32_t n, const double *x,
                             const int32_t *v, int32_t n4)
{
    int32_t best = -1;
    double bd = INFINITY;
    for (int32_t i = 0; i < n; i++) {
        int in = 0;
        for (int32_t k = 0; k < n4 && !in; k++)
            in = v[k] == i;
        double d = 0;
        for (int j = 0; j < 3; j++)
            d += (p[3 * i + j] - x[j]) * (p[3 * i + j] - x[j]);
        if (!in && d < bd) {
            bd = d;
            best = i;
        }
    }
    return best;
}

/* Moves made on t (one point, or two near or far apart, some by several
 * spacings so that the conflict zone can lie off the old star), replayed
 * on a clone with dl_tri_replace: the clone must end with the same tets
 * and pass the checker. A replay inside a transaction must roll back to
 * the same slots, and a change that does not fit must be refused with
 * nothing changed. When the clone has moved another point near the change
 * first, the replay must either be refused or leave the clone Delaunay. */
static void test_replace(int32_t n, int grid, int nmoves)
{
    double *p = random_points(n, 555 + (uint64_t)n, grid);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    CHECK(dl_tri_build(t, p, n, 3, 1, &err) == DL_OK, "build: %s", err.msg);
    dl_tri *u = dl_tri_clone(t, 2, &err);
    uint64_t s = 21;
    double h = grid ? 1.0 : 1.0 / cbrt((double)n);
    int replayed = 0, fit = 1, undo = 1, refused = 1, nbusy = 0, busy_ok = 1,
        busy_refused = 0, busy_geom = 0;
    for (int a = 0; a < nmoves; a++) {
        int m = 1 + (a % 3 == 2);
        double far = a % 5 == 4 ? 2.0 : 0.3;
        int32_t ids[2];
        ids[0] = (int32_t)(dl_order_rand(&s) % (uint64_t)n);
        ids[1] = (ids[0] + (a % 2 ? 1 : n / 2)) % n;
        double x[6];
        for (int k = 0; k < 2; k++)
            for (int j = 0; j < 3; j++)
                x[3 * k + j] = p[3 * ids[k] + j] + far * h * (2 * urand(&s) - 1);
        dl_tri_begin(t);
        int rc = DL_OK;
        for (int k = 0; k < m && rc == DL_OK; k++)
            rc = dl_tri_move(t, ids[k], x + 3 * k, NULL);
        if (rc != DL_OK) {
            dl_tri_rollback(t);
            continue;
        }
        int32_t *kill, *make, nc, nk = net_change(t, &kill, &make, &nc);
        dl_tri_commit(t);
        double old[3];
        memcpy(old, p + 3 * ids[0], sizeof old);
        for (int k = 0; k < m; k++)
            memcpy(p + 3 * ids[k], x + 3 * k, sizeof x / 2);
        int32_t *out = malloc((size_t)(nc + 1) * sizeof *out), *b0, *b1;
        if (a % 7 == 3) { /* in a transaction, then rolled back */
            size_t n0 = snapshot(u, &b0);
            dl_tri_begin(u);
            for (int k = 0; k < m; k++)
                dl_tri_place(u, ids[k], x + 3 * k);
            rc = dl_tri_replace(u, nk, kill, nc, make, m, ids, out);
            dl_tri_rollback(u);
            size_t n1 = snapshot(u, &b1);
            undo &= rc == DL_OK && n0 == n1 &&
                    memcmp(b0, b1, n0 * sizeof *b0) == 0;
            free(b0);
            free(b1);
        }
        if (a % 11 == 5 && nk > 1 && nc > 1) { /* refused, unchanged */
            size_t n0 = snapshot(u, &b0);
            int r1 = dl_tri_replace(u, nk, kill, nc - 1, make, m, ids, out);
            int32_t was = kill[4];
            kill[4] = was == 0 ? 1 : 0; /* a tet that is not there */
            int r2 = dl_tri_replace(u, nk, kill, nc, make, m, ids, out);
            kill[4] = was;
            /* one more tet killed than the new ones replace, far away */
            int32_t far_tet = dl_tri_vertex_tet(u, (ids[0] + n / 3) % n);
            memcpy(kill + 4 * (size_t)nk, dl_tri_tets(u) + 4 * far_tet,
                   4 * sizeof *kill);
            sort_quad(kill + 4 * (size_t)nk);
            int r3 = dl_tri_replace(u, nk + 1, kill, nc, make, m, ids, out);
            size_t n1 = snapshot(u, &b1);
            refused &= r1 == DL_EINTERNAL && r2 == DL_EINTERNAL &&
                       r3 == DL_EINTERNAL &&
                       n0 == n1 && memcmp(b0, b1, n0 * sizeof *b0) == 0;
            free(b0);
            free(b1);
        }
        /* kill holds the tets killed, then those made */
        memcpy(kill + 4 * (size_t)nk, make, 4 * (size_t)nc * sizeof *make);
        int32_t w = m == 1 && a % 4 == 1
                        ? nearest_other(p, n, x, kill, 4 * (nk + nc)) : -1;
        if (w >= 0) { /* the clone moves w towards the change first */
            double y[3];
            for (int j = 0; j < 3; j++)
                y[j] = p[3 * w + j] + 0.25 * (x[j] - p[3 * w + j]);
            if (dl_tri_move(u, w, y, NULL) == DL_OK &&
                dl_tri_move(t, w, y, NULL) == DL_OK) {
                memcpy(p + 3 * w, y, sizeof y);
                nbusy++;
                dl_tri_place(u, ids[0], x);
                rc = dl_tri_replace(u, nk, kill, nc, make, 1, ids, out);
                if (rc != DL_OK) { /* refused: make the move instead */
                    busy_refused++;
                    busy_geom += rc == DL_EGEOM;
                    busy_ok &= rc == DL_EGEOM || rc == DL_EINTERNAL;
                    dl_tri_place(u, ids[0], old);
                    busy_ok &= dl_tri_move(u, ids[0], x, NULL) == DL_OK;
                }
                busy_ok &= dl_tri_check(u, 1, &err) == DL_OK;
                free(kill);
                free(make);
                free(out);
                continue;
            }
            fit = 0; /* the same move on both must work */
        }
        for (int k = 0; k < m; k++)
            dl_tri_place(u, ids[k], x + 3 * k);
        rc = dl_tri_replace(u, nk, kill, nc, make, m, ids, out);
        fit &= rc == DL_OK;
        replayed += rc == DL_OK;
        free(kill);
        free(make);
        free(out);
    }
    CHECK(fit && replayed > nmoves / 2, "replays fit: %d of %d moves "
          "(n=%d grid=%d)", replayed, nmoves, (int)n, grid);
    CHECK(undo, "a replay rolls back slot for slot (n=%d grid=%d)", (int)n,
          grid);
    CHECK(refused, "a change that does not fit is refused, nothing changed "
          "(n=%d grid=%d)", (int)n, grid);
    CHECK(busy_ok && busy_geom > 0 && busy_refused < nbusy,
          "replays after the clone moved a point nearby: %d of %d refused "
          "(%d as not Delaunay here), the rest Delaunay (n=%d grid=%d): %s",
          busy_refused, nbusy, busy_geom, (int)n, grid, err.msg);
    CHECK(dl_tri_check(u, 1, &err) == DL_OK, "after replays: %s", err.msg);
    CHECK(same_tets(t, u), "the replayed copy has the moved copy's tets "
          "(n=%d grid=%d)", (int)n, grid);
    dl_tri *v = dl_tri_new(&err);
    CHECK(dl_tri_build(v, p, n, 5, 1, &err) == DL_OK && same_tets(u, v),
          "and they are the Delaunay of the final points (n=%d grid=%d)",
          (int)n, grid);
    dl_tri_free(t);
    dl_tri_free(u);
    dl_tri_free(v);
    free(p);
}

/* Does a probe of point k at x name what inserting it there does? (k has
 * been removed; the transaction's mark is set.) */
static int probe_matches(dl_tri *t, int32_t k, const double x[3],
                         int32_t hint)
{
    if (dl_tri_probe(t, 1, x, &hint) != 1)
        return -1;
    int32_t *pd, *rd, npf, nrf;
    quad *pf, *rf;
    int32_t npd = probe_lists(t, 1, &k, &pd, &pf, &npf);
    int32_t kill0 = dl_tri_nkilled(t), made0 = dl_tri_ncreated(t);
    int same = -1;
    if (dl_tri_insert(t, k, x, hint, NULL) == DL_OK) {
        int32_t nrd = real_lists(t, kill0, made0, &rd, &rf, &nrf);
        same = npd == nrd && npf == nrf &&
               memcmp(pd, rd, (size_t)npd * sizeof *pd) == 0 &&
               memcmp(pf, rf, (size_t)npf * sizeof *pf) == 0;
        free(rd);
        free(rf);
    }
    free(pd);
    free(pf);
    dl_tri_rollback_to_mark(t);
    return same;
}

/* The probes keep the circumspheres of the tets they test, by slot. A
 * point that moves while its tets stay in their slots (dl_tri_place, and
 * the rollback that puts it back) must not leave the old spheres in use:
 * probe k's position, move a neighbour j of k a little, probe the same
 * position again, and both probes must name what the insertion does. Nor
 * may a slot that a rollback freed, taken by another tet with no point
 * moved: probe one neighbour's hole, undo it, probe another's. */
static void test_probe_moved(int32_t n, int ntries)
{
    double *p = random_points(n, 5 + (uint64_t)n, 0);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    CHECK(dl_tri_build(t, p, n, 3, 1, &err) == DL_OK, "build: %s", err.msg);
    uint64_t s = 17;
    double h = 0.3 / cbrt((double)n);
    int told = 0, same = 1, reused = 0;
    int32_t star[512];
    for (int a = 0; a < ntries; a++) {
        int32_t k = (int32_t)(dl_order_rand(&s) % (uint64_t)n), hint;
        int ns = dl_tri_star(t, k, star, 512);
        if (ns <= 0)
            continue;
        int32_t tv[4]; /* a tet of k's star (the arrays may move later) */
        memcpy(tv, dl_tri_tets(t) + 4 * (size_t)star[a % ns], sizeof tv);
        int32_t j = tv[0] != k ? tv[0] : tv[1];
        if (j < 0)
            continue;
        double x[3], y[3];
        for (int c = 0; c < 3; c++) {
            x[c] = p[3 * k + c] + h * (2 * urand(&s) - 1);
            y[c] = p[3 * j + c] + 0.3 * h * (2 * urand(&s) - 1);
        }
        dl_tri_begin(t);
        if (dl_tri_remove(t, k, &hint, NULL) != DL_OK) {
            dl_tri_rollback(t);
            continue;
        }
        dl_tri_mark(t);
        int m0 = probe_matches(t, k, x, hint);
        int m1 = dl_tri_place(t, j, y) == DL_OK
                     ? probe_matches(t, k, x, hint) : 0;
        /* (the rollback to the mark put j back) Slots that a rollback to
         * the mark frees, with no point moved, go to the next removal's
         * tets: a second neighbour's hole is probed, then a third's. */
        int m2 = 1;
        int32_t j2 = tv[2] != k ? tv[2] : tv[3], j3 = tv[3] != k ? tv[3] : tv[2];
        if (j2 >= 0 && j3 >= 0 && j2 != j && j3 != j && j2 != j3) {
            int32_t h2;
            if (dl_tri_remove(t, j2, &h2, NULL) == DL_OK) {
                int32_t h1 = hint;
                if (dl_tri_tets(t)[4 * (size_t)hint] != DL_DEAD)
                    dl_tri_probe(t, 1, x, &h1);
                dl_tri_rollback_to_mark(t);
                if (dl_tri_remove(t, j3, &h2, NULL) == DL_OK &&
                    dl_tri_tets(t)[4 * (size_t)hint] != DL_DEAD)
                    m2 = probe_matches(t, k, x, hint);
                dl_tri_rollback_to_mark(t);
                reused += m2 >= 0;
            }
        }
        dl_tri_rollback(t); /* j goes back: the next probes see that too */
        told += m0 >= 0 && m1 >= 0;
        same &= m0 != 0 && m1 != 0 && m2 != 0;
    }
    CHECK(reused > ntries / 4, "probes after a removal undone: %d of %d",
          reused, ntries);
    CHECK(same, "probes after a neighbour moved name what the insertion "
          "does (n=%d)", (int)n);
    CHECK(told > ntries / 2, "probes after a move: %d of %d told", told,
          ntries);
    CHECK(dl_tri_check(t, 1, &err) == DL_OK, "after probes: %s", err.msg);
    dl_tri_free(t);
    free(p);
}

/* dl_tri_sort_tet against every arrangement of four ids, distinct or
 * with ties, negative ones (DL_DEAD) included: each must come out as the
 * ascending sequence of the same ids. */
static void test_sort_tet(void)
{
    static const int32_t sets[][4] = {
        {0, 1, 2, 3}, {-1, 7, 7, 900000}, {5, 5, 5, 5}, {2, 2, 9, 9},
        {-3, -2, 0, 2147483647}, {1, 1, 1, 4}
    };
    for (size_t k = 0; k < sizeof sets / sizeof sets[0]; k++)
        for (int code = 0; code < 256; code++) {
            int32_t v[4];
            int used[4] = {0};
            int ok = 1;
            for (int j = 0; j < 4; j++) {
                int i = (code >> 2 * j) & 3;
                ok &= !used[i];
                used[i] = 1;
                v[j] = sets[k][i];
            }
            if (!ok)
                continue; /* not a permutation */
            dl_tri_sort_tet(v);
            CHECK(memcmp(v, sets[k], sizeof v) == 0,
                  "sort_tet of set %d arrangement %d: %d %d %d %d", (int)k,
                  code, (int)v[0], (int)v[1], (int)v[2], (int)v[3]);
        }
}

/* One triangulation rebuilt with sets of other sizes, larger and smaller
 * (its arrays and the renumbering's spare then hold more or fewer slots
 * than the build needs): each build is the one a fresh triangulation
 * makes, slot for slot, and passes the checker; moves after it work. */
static void test_rebuild_sizes(void)
{
    /* 74000 after 70000: within a sixteenth of the arrays, which a build
     * keeps and then grows as it goes */
    static const int32_t sizes[] = {2000, 70000, 74000, 500, 30000, 4};
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        int32_t n = sizes[k];
        double *p = random_points(n, 77 + (uint64_t)k, 0);
        dl_tri *u = dl_tri_new(&err);
        CHECK(dl_tri_build(t, p, n, 5, 2, &err) == DL_OK &&
              dl_tri_build(u, p, n, 5, 2, &err) == DL_OK, "build n=%d: %s",
              (int)n, err.msg);
        int32_t *a = NULL, *b = NULL;
        size_t na = snapshot(t, &a), nb = snapshot(u, &b);
        CHECK(na == nb && memcmp(a, b, na * sizeof *a) == 0, "n=%d: a "
              "reused triangulation gives other slots", (int)n);
        CHECK(dl_tri_check(t, 1, &err) == DL_OK, "check n=%d: %s", (int)n,
              err.msg);
        /* a few moves in the renumbered slots */
        uint64_t seed = 3 + (uint64_t)k;
        int bad = 0;
        for (int m = 0; m < 50 && n > 8; m++) {
            int32_t v = (int32_t)(dl_order_rand(&seed) % (uint64_t)n);
            double q[3];
            for (int j = 0; j < 3; j++)
                q[j] = p[3 * v + j] + 1e-3 * (urand(&seed) - 0.5);
            int rc = dl_tri_move(t, v, q, &err);
            bad += rc != DL_OK && rc != DL_EGEOM;
        }
        CHECK(bad == 0 && dl_tri_check(t, 1, &err) == DL_OK,
              "n=%d: moves after a rebuild: %d failed, %s", (int)n, bad,
              err.msg);
        free(a);
        free(b);
        dl_tri_free(u);
        free(p);
    }
    dl_tri_free(t);
}

int main(void)
{
    test_sort_tet();
    test_build(4, 0);
    test_build(5, 0);
    test_build(100, 0);
    test_build(20000, 0);
    test_build(27, 1);
    test_build(1000, 1);
    test_build_regions(70000, 0);
    test_build_regions(74088, 1);
    test_rebuild_sizes();
    test_moves(200, 0, 600);
    test_moves(3000, 0, 1500);
    test_moves(125, 1, 300);
    test_probe(300, 0, 400, 200);
    test_probe(3000, 0, 600, 450);
    test_probe(216, 1, 300, 100);
    test_probe_moved(400, 2000);
    test_replace(300, 0, 600);
    test_replace(3000, 0, 900);
    test_replace(216, 1, 400);
    TEST_REPORT("test_kernel");
}
