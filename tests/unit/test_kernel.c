/* test_kernel.c: the dynamic Delaunay triangulation (core/delaunay.c).
 * Oracles: the invariant checker with local Delaunay of every face, and
 * uniqueness: with symbolic perturbation the Delaunay triangulation of a
 * point set is unique, so after any sequence of moves the tets must be
 * exactly those of a fresh build of the final points. Rollback must restore
 * the previous state slot for slot. */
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
    int rc = dl_tri_build(t, p, n, 7, &err);
    CHECK(rc == DL_OK, "build n=%d grid=%d: %s", (int)n, grid, err.msg);
    rc = dl_tri_check(t, 1, &err);
    CHECK(rc == DL_OK, "check n=%d grid=%d: %s", (int)n, grid, err.msg);
    /* another insertion order gives the same triangulation */
    dl_tri *u = dl_tri_new(&err);
    rc = dl_tri_build(u, p, n, 99, &err);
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

static void test_moves(int32_t n, int grid, int nmoves)
{
    double *p = random_points(n, 1000 + (uint64_t)n, grid);
    dl_err err = {0};
    dl_tri *t = dl_tri_new(&err);
    CHECK(dl_tri_build(t, p, n, 3, &err) == DL_OK, "build: %s", err.msg);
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
    CHECK(dl_tri_build(u, p, n, 11, &err) == DL_OK, "rebuild: %s", err.msg);
    CHECK(same_tets(t, u), "moves give the Delaunay of the final points "
          "(n=%d grid=%d)", (int)n, grid);
    dl_tri_free(u);
    dl_tri_free(t);
    free(p);
}

int main(void)
{
    test_build(4, 0);
    test_build(5, 0);
    test_build(100, 0);
    test_build(20000, 0);
    test_build(27, 1);
    test_build(1000, 1);
    test_moves(200, 0, 600);
    test_moves(3000, 0, 1500);
    test_moves(125, 1, 300);
    TEST_REPORT("test_kernel");
}
