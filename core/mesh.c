/* mesh.c: the plain mesh that crosses the core's boundary (mesh.h):
 * freeing, vertex positions with periodic offsets, and the index checks that
 * every mesh from outside passes before any geometry touches it. */
#include "mesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "parallel.h"

void dl_mesh_free(dl_mesh *m)
{
    if (m == NULL)
        return;
    free(m->xyz);
    free(m->tet);
    free(m->offset);
    memset(m, 0, sizeof *m);
}

void dl_mesh_vertex(const dl_mesh *m, int32_t t, int k, double p[3])
{
    const double *x = m->xyz + 3 * (int64_t)m->tet[4 * (int64_t)t + k];
    if (m->periodic && m->offset != NULL) {
        const int8_t *o = m->offset + 12 * (int64_t)t + 3 * k;
        for (int j = 0; j < 3; j++)
            p[j] = x[j] + (double)o[j] * m->box[j];
    } else {
        for (int j = 0; j < 3; j++)
            p[j] = x[j];
    }
}

/* Counts and arrays are consistent with each other. */
static int check_shape(const dl_mesh *m, dl_err *err)
{
    if (m->np < 0)
        return dl_err_set(err, DL_EINPUT, "n_points = %d: must not be "
                          "negative", (int)m->np);
    if (m->nt < 0)
        return dl_err_set(err, DL_EINPUT, "n_tetrahedra = %d: must not be "
                          "negative", (int)m->nt);
    if (m->np > 0 && m->xyz == NULL)
        return dl_err_set(err, DL_EINPUT, "points: missing (n_points = %d)",
                          (int)m->np);
    if (m->nt > 0 && m->tet == NULL)
        return dl_err_set(err, DL_EINPUT, "tetrahedra: missing "
                          "(n_tetrahedra = %d)", (int)m->nt);
    if (!m->periodic)
        return DL_OK;
    for (int j = 0; j < 3; j++)
        if (!(m->box[j] > 0.0 && isfinite(m->box[j])))
            return dl_err_set(err, DL_EINPUT, "box[%d] = %.17g: must be "
                              "positive and finite", j, m->box[j]);
    if (m->nt > 0 && m->offset == NULL)
        return dl_err_set(err, DL_EINPUT, "offsets: missing for a periodic "
                          "mesh (n_tetrahedra = %d)", (int)m->nt);
    return DL_OK;
}

/* Tet t: indices in range and pairwise distinct; periodic offsets in
 * -1..1. A periodic tet with two copies of one point is refused too: such a
 * triangulation is not a simplicial complex on the torus. */
static int check_tet(const dl_mesh *m, int32_t t, dl_err *err)
{
    const int32_t *v = m->tet + 4 * (int64_t)t;
    for (int k = 0; k < 4; k++) {
        if (v[k] < 0 || v[k] >= m->np)
            return dl_err_set(err, DL_EINPUT, "tetrahedra[%d][%d] = %d: "
                              "index out of range (n_points = %d)", (int)t,
                              k, (int)v[k], (int)m->np);
        for (int i = 0; i < k; i++)
            if (v[i] == v[k])
                return dl_err_set(err, DL_EINPUT, "tetrahedra[%d][%d] = %d:"
                                  " repeats tetrahedra[%d][%d]", (int)t, k,
                                  (int)v[k], (int)t, i);
    }
    if (!m->periodic)
        return DL_OK;
    const int8_t *o = m->offset + 12 * (int64_t)t;
    for (int k = 0; k < 12; k++)
        if (o[k] < -1 || o[k] > 1)
            return dl_err_set(err, DL_EINPUT, "offsets[%d][%d][%d] = %d: "
                              "must be -1, 0 or 1", (int)t, k / 3, k % 3,
                              (int)o[k]);
    return DL_OK;
}

int dl_mesh_validate(const dl_mesh *m, dl_err *err)
{
    if (m == NULL)
        return dl_err_set(err, DL_EINPUT, "mesh: missing");
    int rc = check_shape(m, err);
    if (rc != DL_OK)
        return rc;
    for (int32_t t = 0; t < m->nt; t++) {
        rc = check_tet(m, t, err);
        if (rc != DL_OK)
            return rc;
    }
    return DL_OK;
}

/* ---------- canonical order ---------- */

typedef struct tetrec {
    int32_t v[4];
    int8_t off[12];
} tetrec;

/* Vertex a of r before vertex b: by index, then offset (a tiny periodic
 * set may hold two copies of one point in a tet). */
static int vless(const tetrec *r, int a, int b)
{
    if (r->v[a] != r->v[b])
        return r->v[a] < r->v[b];
    return memcmp(r->off + 3 * a, r->off + 3 * b, 3) < 0;
}

/* The even permutation of r that puts its least vertex first and the least
 * of the other three second: one of the 12 rotations that keep the
 * orientation, the same whichever of them r started as. */
static void rotate_canonical(tetrec *r)
{
    static const int first[4][4] = {
        {0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};
    int m = 0;
    for (int k = 1; k < 4; k++)
        if (vless(r, k, m))
            m = k;
    tetrec a = *r;
    for (int k = 0; k < 4; k++) {
        r->v[k] = a.v[first[m][k]];
        memcpy(r->off + 3 * k, a.off + 3 * first[m][k], 3);
    }
    int c = 1;
    for (int k = 2; k < 4; k++)
        if (vless(r, k, c))
            c = k;
    a = *r;
    for (int k = 0; k < 3; k++) { /* a cyclic shift of the last three */
        int from = 1 + (c - 1 + k) % 3;
        r->v[1 + k] = a.v[from];
        memcpy(r->off + 3 * (1 + k), a.off + 3 * from, 3);
    }
}

static int cmp_tetrec(const void *pa, const void *pb)
{
    const tetrec *a = pa, *b = pb;
    for (int k = 0; k < 4; k++)
        if (a->v[k] != b->v[k])
            return a->v[k] < b->v[k] ? -1 : 1;
    return memcmp(a->off, b->off, sizeof a->off);
}

/* Tet t of m as a record, in its canonical rotation. */
static void canonical_rec(const dl_mesh *m, int32_t t, tetrec *r)
{
    memcpy(r->v, m->tet + 4 * (size_t)t, sizeof r->v);
    if (m->offset != NULL)
        memcpy(r->off, m->offset + 12 * (size_t)t, sizeof r->off);
    else
        memset(r->off, 0, sizeof r->off);
    rotate_canonical(r);
}

/* Sorts a run of records: by insertion when short, as the runs of one
 * least vertex are (about 6 tets). */
static void sort_run(tetrec *r, int32_t n)
{
    if (n > 32) {
        qsort(r, (size_t)n, sizeof *r, cmp_tetrec);
        return;
    }
    for (int32_t i = 1; i < n; i++) {
        tetrec x = r[i];
        int32_t j = i;
        for (; j > 0 && cmp_tetrec(&r[j - 1], &x) > 0; j--)
            r[j] = r[j - 1];
        r[j] = x;
    }
}

/* The least vertex of tet t, or -1 when an index is out of range (then
 * counting cannot hold it). */
static int32_t least_vertex(const dl_mesh *m, int32_t t)
{
    const int32_t *v = m->tet + 4 * (size_t)t;
    int32_t lo = v[0];
    for (int k = 1; k < 4; k++)
        lo = v[k] < lo ? v[k] : lo;
    return lo >= 0 && lo < m->np ? lo : -1;
}

/* Counting sort on the least vertex (dl_parallel_places), then each run
 * sorted alone: linear time, where one qsort was 40% of the output phase.
 * The tets are cut in two halves, keyed and placed on two threads, and the
 * runs sorted in parallel: the order does not depend on that (cmp_tetrec
 * is total; equal records are equal bytes). */
typedef struct sort_job {
    dl_mesh *m;
    tetrec *r;
    int32_t *place;  /* per tet: its least vertex, then its place */
    int32_t *start;  /* np + 1: where each run begins */
    int stage;       /* 0 keys, 1 place, 2 sort runs, 3 write back */
    int bad;         /* a half met an index out of range (set by both) */
} sort_job;

static void sort_half(void *arg, int32_t k)
{
    sort_job *j = arg;
    dl_mesh *m = j->m;
    int32_t lo, hi;
    dl_half(m->nt, k, &lo, &hi);
    for (int32_t t = lo; t < hi; t++) {
        if (j->stage == 0) {
            int32_t v = least_vertex(m, t);
            if (v < 0) {
                __atomic_store_n(&j->bad, 1, __ATOMIC_RELAXED);
                return;
            }
            j->place[t] = v;
        } else {
            canonical_rec(m, t, &j->r[j->place[t]]);
        }
    }
}

static void sort_chunk(void *arg, int32_t c)
{
    sort_job *j = arg;
    dl_mesh *m = j->m;
    if (j->stage == 2) {
        int32_t hi = dl_chunk_end(m->np, c);
        for (int32_t i = c * DL_CHUNK; i < hi; i++)
            sort_run(j->r + j->start[i], j->start[i + 1] - j->start[i]);
        return;
    }
    int32_t hi = dl_chunk_end(m->nt, c);
    for (int32_t t = c * DL_CHUNK; t < hi; t++) {
        memcpy(m->tet + 4 * (size_t)t, j->r[t].v, sizeof j->r[t].v);
        if (m->offset != NULL)
            memcpy(m->offset + 12 * (size_t)t, j->r[t].off,
                   sizeof j->r[t].off);
    }
}

static void sort_stage(sort_job *j, int threads, int stage)
{
    j->stage = stage;
    if (stage >= 2) {
        int32_t n = stage == 2 ? j->m->np : j->m->nt;
        if (threads < 2 ||
            dl_parallel_for(threads, dl_chunks(n), sort_chunk, j) != DL_OK)
            for (int32_t c = 0; c < dl_chunks(n); c++)
                sort_chunk(j, c);
        return;
    }
    dl_parallel_halves(threads, sort_half, j);
}

int dl_mesh_sort(dl_mesh *m, int threads)
{
    if (m->nt == 0)
        return DL_OK;
    int32_t np = m->np > 0 ? m->np : 0;
    /* 64 bytes a tet, written once in no cache-friendly order */
    sort_job j = {m, dl_big_realloc(NULL, (size_t)m->nt * sizeof *j.r),
                  malloc((size_t)m->nt * sizeof(int32_t)),
                  malloc(((size_t)np + 1) * sizeof(int32_t)), 0, 0};
    int rc = DL_ENOMEM;
    if (j.r == NULL || j.place == NULL || j.start == NULL)
        goto done;
    sort_stage(&j, threads, 0);
    if (j.bad) {
        /* one qsort over everything, in the canonical rotations */
        for (int32_t t = 0; t < m->nt; t++)
            canonical_rec(m, t, &j.r[t]);
        qsort(j.r, (size_t)m->nt, sizeof *j.r, cmp_tetrec);
    } else {
        if (dl_parallel_places(threads, m->nt, np, j.place, j.start) < 0)
            goto done;
        sort_stage(&j, threads, 1);
        sort_stage(&j, threads, 2);
    }
    sort_stage(&j, threads, 3);
    rc = DL_OK;
done:
    free(j.r);
    free(j.place);
    free(j.start);
    return rc;
}
