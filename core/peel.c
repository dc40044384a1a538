/* peel.c: peeling the slivers that the perturbation pushed to the boundary
 * of a bounded set (the paper: "the remaining slivers migrate to the
 * boundary where they can be peeled off").
 * A bad tet is peeled when it touches the current boundary: by a face, or
 * with all four vertices on it (flat tets of the skin between the convex hull
 * and the outer layer of points often touch it only that way; the repair's
 * skin vertices count as boundary from the start, so that what the repair
 * left to peeling is peeled). Each peel
 * exposes more faces and vertices, so the boundary moves in until every tet
 * that touches it is good. Then a bad tet that one good tet shields from the
 * boundary goes too, with the good tets between (mark_shields), and the
 * boundary moves in again. The peeled set is the closure of these rules,
 * whatever the order, so the result does not depend on slot order. */
#include <stdlib.h>
#include <string.h>

#include "engine_internal.h"

typedef struct peeler {
    const dl_space *s;
    uint8_t *skip;      /* per slot: peeled */
    uint8_t *bvert;     /* per vertex: on the current boundary */
    uint8_t *queued;    /* per slot */
    int32_t *ring;      /* FIFO of slots, capacity ns + 1 */
    int32_t cap, head, count;
    double thr;
} peeler;


static int face_exposed(const peeler *p, int32_t t)
{
    const int32_t *nb = dl_tri_nbrs(p->s->tri);
    for (int i = 0; i < 4; i++) {
        int32_t m = nb[4 * (size_t)t + i] >> 2;
        if (p->skip[m] || !dl_space_kept(p->s, m))
            return 1;
    }
    return 0;
}

static int touches_boundary(const peeler *p, int32_t t)
{
    const int32_t *v = dl_tri_tets(p->s->tri) + 4 * (size_t)t;
    return face_exposed(p, t) || (p->bvert[v[0]] && p->bvert[v[1]] &&
                                  p->bvert[v[2]] && p->bvert[v[3]]);
}

static void enqueue(peeler *p, int32_t t)
{
    if (p->skip[t] || p->queued[t] || !dl_space_kept(p->s, t))
        return;
    p->ring[(p->head + p->count) % p->cap] = t;
    p->count++;
    p->queued[t] = 1;
}

/* v joins the boundary: the tets around it may now touch it. */
static void expose_vertex(peeler *p, int32_t v)
{
    if (p->bvert[v])
        return;
    p->bvert[v] = 1;
    int32_t star[512];
    int n = dl_tri_star(p->s->tri, v, star, 512);
    if (n < 0)
        n = n == -(1 << 30) ? 0 : 512;
    for (int k = 0; k < n; k++)
        enqueue(p, star[k]);
}

static void peel_one(peeler *p, int32_t t)
{
    const int32_t *tv = dl_tri_tets(p->s->tri) + 4 * (size_t)t;
    const int32_t *nb = dl_tri_nbrs(p->s->tri);
    p->skip[t] = 1;
    for (int i = 0; i < 4; i++)
        enqueue(p, nb[4 * (size_t)t + i] >> 2);
    for (int i = 0; i < 4; i++)
        expose_vertex(p, tv[i]);
}

/* Drains the FIFO: peels every bad tet that touches the boundary, and
 * those that this exposes; returns how many. */
static int32_t peel_closure(peeler *p)
{
    int32_t peeled = 0;
    while (p->count > 0) {
        int32_t t = p->ring[p->head];
        p->head = (p->head + 1) % p->cap;
        p->count--;
        p->queued[t] = 0;
        if (p->skip[t] || !touches_boundary(p, t) ||
            dl_space_min_dihedral(p->s, t) >= p->thr)
            continue;
        peel_one(p, t);
        peeled++;
    }
    return peeled;
}

/* Is tet t, not peeled, below the bar with at least k boundary vertices?
 * The vertex count is the cheap test, so it comes before the angle. */
static int bad_near(const peeler *p, int32_t t, int k)
{
    const int32_t *v = dl_tri_tets(p->s->tri) + 4 * (size_t)t;
    return !p->skip[t] && dl_space_kept(p->s, t) &&
           p->bvert[v[0]] + p->bvert[v[1]] + p->bvert[v[2]] + p->bvert[v[3]] >=
               k &&
           dl_space_min_dihedral(p->s, t) < p->thr;
}

/* Bad tets one good tet away from the boundary. In the outer layer, where
 * the repair stalls with points at the impact bound, a bad tet is often
 * shielded by a good one that touches the boundary, and would stay (an
 * unseen 100k jittered set kept one tet of 17.40 degrees so, under a good
 * tet with a hull face). It goes with every neighbour of it that touches
 * the boundary: all of them, so that no choice depends on slot order.
 * Such a tet shares a face with its shield, so it has two boundary vertices
 * at least: that test comes before the angle. Marks the shields in mark;
 * returns how many. */
static int32_t mark_shields(const peeler *p, uint8_t *mark)
{
    const int32_t *nb = dl_tri_nbrs(p->s->tri);
    int32_t ns = dl_tri_nslots(p->s->tri), n = 0;
    for (int32_t t = 0; t < ns; t++) {
        if (!bad_near(p, t, 2))
            continue;
        for (int i = 0; i < 4; i++) {
            int32_t m = nb[4 * (size_t)t + i] >> 2;
            if (!mark[m] && !p->skip[m] && dl_space_kept(p->s, m) &&
                touches_boundary(p, m)) {
                mark[m] = 1;
                n++;
            }
        }
    }
    return n;
}

/* Bad tets two tets away from the boundary, behind a good tet and its
 * good neighbour that touches the boundary. With snapped box faces the
 * repair gives up the tets it stalls on a layer under the face (repair.c),
 * under good tets that peeling would otherwise stop at. Each such bad tet
 * goes with every pair of its neighbour and that neighbour's neighbour
 * that touches the boundary, all of them, so that no choice depends on
 * slot order. Marks the pairs in mark; returns how many tets. */
static int32_t mark_far_shields(const peeler *p, uint8_t *mark)
{
    const int32_t *nb = dl_tri_nbrs(p->s->tri);
    int32_t ns = dl_tri_nslots(p->s->tri), n = 0;
    for (int32_t t = 0; t < ns; t++) {
        if (!bad_near(p, t, 1))
            continue;
        for (int i = 0; i < 4; i++) {
            int32_t g = nb[4 * (size_t)t + i] >> 2;
            if (p->skip[g] || !dl_space_kept(p->s, g))
                continue;
            for (int j = 0; j < 4; j++) {
                int32_t m = nb[4 * (size_t)g + j] >> 2;
                if (m == t || p->skip[m] || !dl_space_kept(p->s, m) ||
                    !touches_boundary(p, m))
                    continue;
                n += !mark[g] + !mark[m];
                mark[g] = mark[m] = 1;
            }
        }
    }
    return n;
}

/* The boundary at the start, in sequential passes over the slots (looking
 * at every tet's neighbours would cost a cache miss per face at a million
 * points): the hull's vertices are the finite vertices of the infinite
 * tets, and the tets behind the hull faces touch the boundary, as do those
 * with four boundary vertices. */
static void initial_boundary(peeler *p, uint8_t *touch)
{
    const int32_t *tv = dl_tri_tets(p->s->tri);
    int32_t ns = dl_tri_nslots(p->s->tri);
    for (int32_t t = 0; t < ns; t++) {
        int32_t f[3], behind;
        if (dl_space_hull_facet(p->s, t, f, &behind)) {
            p->bvert[f[0]] = p->bvert[f[1]] = p->bvert[f[2]] = 1;
            touch[behind] = 1;
        }
    }
    for (int32_t t = 0; t < ns; t++) {
        const int32_t *v = tv + 4 * (size_t)t;
        if (!touch[t] && dl_space_kept(p->s, t) && p->bvert[v[0]] &&
            p->bvert[v[1]] && p->bvert[v[2]] && p->bvert[v[3]])
            touch[t] = 1;
    }
}

/* The bar without a target. The worst tet that does not touch the
 * boundary is what the repair reached, and peeling below it costs nothing
 * in quality. But that tet often lies in the outer layer, next to the skin,
 * with its vertices at the impact bound: there the repair stalls, and the
 * bar would stay below the skin's own (a 100k jittered set: 17.09 degrees,
 * 18.0002 with the skin's bar, 0.15% more tets peeled). So the bar is at
 * least the skin's, unless the deep tets (no vertex on the boundary) are
 * worse: peeling cannot lift the result above them, only eat into them.
 * Found in blocks of slots in parallel, each with its own minima. */
#define PEEL_BLOCK 65536

typedef struct interior {
    const peeler *p;
    const uint8_t *touch;
    double *min;  /* per block, off the boundary; 90 when none */
    double *deep; /* per block, no boundary vertex; 90 when none */
    uint8_t *any;
} interior;

static int deep_tet(const peeler *p, const int32_t *v)
{
    return !p->bvert[v[0]] && !p->bvert[v[1]] && !p->bvert[v[2]] &&
           !p->bvert[v[3]];
}

static void interior_block(void *ctx, int32_t b)
{
    interior *in = ctx;
    const dl_space *s = in->p->s;
    int32_t lo = b * PEEL_BLOCK, hi = lo + PEEL_BLOCK;
    if (hi > dl_tri_nslots(s->tri))
        hi = dl_tri_nslots(s->tri);
    const int32_t *tv = dl_tri_tets(s->tri);
    double m = 90, d = 90;
    for (int32_t t = lo; t < hi; t++)
        if (!in->touch[t] && dl_space_kept(s, t)) {
            double q = dl_space_min_dihedral(s, t);
            in->any[b] = 1;
            m = q < m ? q : m;
            if (q < d && deep_tet(in->p, tv + 4 * (size_t)t))
                d = q;
        }
    in->min[b] = m;
    in->deep[b] = d;
}

static int default_bar(const peeler *p, const uint8_t *touch, int threads,
                       double *out)
{
    int32_t nb = dl_tri_nslots(p->s->tri) / PEEL_BLOCK + 1;
    interior in = {p, touch, malloc((size_t)nb * sizeof(double)),
                   malloc((size_t)nb * sizeof(double)), calloc((size_t)nb, 1)};
    int rc = DL_ENOMEM;
    if (in.min != NULL && in.deep != NULL && in.any != NULL)
        rc = dl_parallel_for(threads, nb, interior_block, &in);
    double m = 90, d = 90;
    int any = 0;
    for (int32_t b = 0; rc == DL_OK && b < nb; b++)
        if (in.any[b]) {
            any = 1;
            m = in.min[b] < m ? in.min[b] : m;
            d = in.deep[b] < d ? in.deep[b] : d;
        }
    double skin = d < DL_SLIVER_DIHEDRAL ? d : DL_SLIVER_DIHEDRAL;
    *out = !any ? DL_SLIVER_DIHEDRAL : m > skin ? m : skin;
    free(in.min);
    free(in.deep);
    free(in.any);
    return rc;
}

int dl_peel(const dl_space *s, const dl_peel_rules *rules, int threads,
            uint8_t *skip, int32_t *npeeled)
{
    int32_t ns = dl_tri_nslots(s->tri);
    const uint8_t *skin = rules->skin;
    peeler p = {s, skip, NULL, NULL, NULL, ns + 1, 0, 0, rules->bar};
    p.bvert = calloc((size_t)dl_tri_npoints(s->tri) + 1, 1);
    p.queued = calloc((size_t)ns + 1, 1);
    p.ring = malloc(((size_t)ns + 1) * sizeof *p.ring);
    uint8_t *touch = calloc((size_t)ns + 1, 1);
    int rc = DL_ENOMEM;
    if (p.bvert == NULL || p.queued == NULL || p.ring == NULL ||
        touch == NULL)
        goto done;
    for (int32_t v = 0; skin != NULL && v < dl_tri_npoints(s->tri); v++)
        p.bvert[v] = skin[v];
    initial_boundary(&p, touch);
    if (p.thr <= 0 && (rc = default_bar(&p, touch, threads, &p.thr)))
        goto done;
    /* with snapped faces the tets the repair gave up are peeling's, deep
     * or not: they must not lower the bar */
    if (p.thr < rules->floor)
        p.thr = rules->floor;
    for (int32_t t = 0; t < ns; t++)
        if (touch[t])
            enqueue(&p, t);
    int32_t peeled = peel_closure(&p), k;
    memset(touch, 0, (size_t)ns + 1); /* from here: the shields */
    while ((k = mark_shields(&p, touch)) > 0 ||
           (rules->far_shields && (k = mark_far_shields(&p, touch)) > 0)) {
        for (int32_t t = 0; t < ns; t++)
            if (touch[t]) {
                touch[t] = 0;
                peel_one(&p, t);
            }
        peeled += k + peel_closure(&p);
    }
    *npeeled = peeled;
    rc = DL_OK;
done:
    free(touch);
    free(p.bvert);
    free(p.queued);
    free(p.ring);
    return rc;
}
