/* box.c: the faces of a bounded set's bounding box.
 * The convex hull of a cube-shaped set has a few large facets over a layer
 * of points at uneven depths, and the tets between them are flat: moves of
 * phi N(p) cannot unflatten a whole layer, so by default they are peeled
 * (9% of the tets of a 10k jittered cube). But every point of that layer
 * that lies within its impact ball of a plane can be moved onto it
 * exactly, and a plane of the box can hold points exactly (a coordinate is
 * kept, never computed), so the layer becomes a flat face, as on a
 * box-shaped set, and the tets below it are ordinary ones, for the pass
 * and the repair.
 *
 * Snapping is asked for (dl_options.snap_box). Sides of the box that
 * already are faces of the hull (box-shaped sets: their points are pinned
 * as they are) are left alone. On every other side the plane goes as far
 * in as the outermost points allow: each point outside it must reach it
 * within its ball, sharing the ball with the other planes it may have to
 * reach near an edge or a corner. Every point within its ball of the plane
 * is then moved onto it, and what is left of its ball is its room to move
 * within the face (engine_internal.h: dl_engine_reach). The points left
 * just under a plane are pushed away from it (push_point). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine_internal.h"

/* The bounding box of the original points. */
static void bounding_box(const dl_engine *e, double lo[3], double hi[3])
{
    for (int a = 0; a < 3; a++) {
        lo[a] = hi[a] = e->orig[a];
        for (int32_t i = 1; i < e->n; i++) {
            double c = e->orig[3 * (size_t)i + a];
            lo[a] = c < lo[a] ? c : lo[a];
            hi[a] = c > hi[a] ? c : hi[a];
        }
    }
}

/* Side k of the box: axis k / 2, the low side when k is even. */
static double side_depth(const double *x, int k, const double ext[6])
{
    return k % 2 == 0 ? x[k / 2] - ext[k] : ext[k] - x[k / 2];
}

/* Which sides are faces of the hull already: a pinned point lies on it. */
static unsigned flat_sides(const dl_engine *e, const double ext[6])
{
    unsigned flat = 0;
    for (int32_t i = 0; e->fix != NULL && i < e->n; i++)
        for (int k = 0; k < 6; k++)
            if ((e->fix[i] >> (k / 2) & 1u) &&
                e->orig[3 * (size_t)i + k / 2] == ext[k])
                flat |= 1u << k;
    return flat;
}

/* The sides point i may have to reach: those it is nearer to than the
 * largest ball, as no plane lies deeper than that. */
static unsigned near_sides(const dl_engine *e, int32_t i, unsigned snap,
                           const double ext[6], double rmax)
{
    unsigned near = 0;
    for (int k = 0; k < 6; k++)
        if ((snap >> k & 1u) &&
            side_depth(e->orig + 3 * (size_t)i, k, ext) < rmax)
            near |= 1u << k;
    return near;
}

/* The plane of each side in snap: as deep as the points outside it can
 * follow, each with its ball shared among the sides it is near. */
static void place_planes(const dl_engine *e, unsigned snap,
                         const double ext[6], double plane[6])
{
    double rmax = 0;
    for (int32_t i = 0; i < e->n; i++)
        rmax = fmax(rmax, dl_engine_ball(e, i));
    for (int k = 0; k < 6; k++)
        plane[k] = ext[k];
    double deep[6] = {INFINITY, INFINITY, INFINITY, INFINITY, INFINITY,
                      INFINITY};
    for (int32_t i = 0; i < e->n; i++) {
        unsigned near = near_sides(e, i, snap, ext, rmax);
        if (near == 0)
            continue;
        double share = dl_engine_ball(e, i) /
                       sqrt((double)__builtin_popcount(near));
        for (int k = 0; k < 6; k++)
            if (near >> k & 1u)
                deep[k] = fmin(deep[k],
                               side_depth(e->orig + 3 * (size_t)i, k, ext) +
                                   share);
    }
    for (int k = 0; k < 6; k++)
        if ((snap >> k & 1u) && isfinite(deep[k]))
            plane[k] = k % 2 == 0 ? ext[k] + deep[k] : ext[k] - deep[k];
}

/* A point left just under a plane would lie over the face's triangles in
 * flat tets: the points of a jittered cube's outer layer that lie too deep
 * to reach the plane (half of them) stay as a thinner sheet 0.15-0.45
 * spacings under it. So such a point's home moves away from the plane,
 * towards PUSH_GAP balls deep, by at most PUSH_SHARE of what its ball has
 * left; the rest is its room to move (dl_engine_reach). Half, not more: a
 * tet of four points pushed by 3/4 of their balls had too little room
 * left to lift it (an unseen 100k jittered cube: stuck at 16.69 degrees
 * with 3/4, 18.0009 with 1/2). */
#define PUSH_GAP 3.0
#define PUSH_SHARE 0.5

static void push_point(const dl_engine *e, int32_t i, unsigned snap,
                       const double plane[6], double left, double *home,
                       const uint8_t *fix)
{
    const double *x = e->orig + 3 * (size_t)i;
    double r = dl_engine_ball(e, i), budget = PUSH_SHARE * left;
    for (int k = 0; k < 6 && budget > 0; k++) {
        int a = k / 2;
        if (!(snap >> k & 1u) || (fix[i] >> a & 1u))
            continue;
        double depth = k % 2 == 0 ? x[a] - plane[k] : plane[k] - x[a];
        double push = fmin(budget, PUSH_GAP * r - depth);
        if (depth <= 0 || push <= 0)
            continue;
        double to = k % 2 == 0 ? x[a] + push : x[a] - push;
        if (!(to > plane[k & ~1] && to < plane[k | 1]))
            continue; /* a slab too thin to push into */
        home[a] = to;
        budget -= push;
    }
}

/* Moves point i onto the planes it can reach, into home (3 coordinates),
 * setting its bits in fix: first those it lies outside of (it must), then
 * those within what is left of its ball, in side order. */
static void snap_point(const dl_engine *e, int32_t i, unsigned snap,
                       const double plane[6], double *home, uint8_t *fix)
{
    const double *x = e->orig + 3 * (size_t)i;
    double r = dl_engine_ball(e, i), used = 0;
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k < 6; k++) {
            int a = k / 2;
            if (!(snap >> k & 1u) || (fix[i] >> a & 1u))
                continue;
            double d = x[a] - plane[k];
            int outside = k % 2 == 0 ? d < 0 : d > 0;
            if (pass == 0 ? !outside : used + d * d > r * r)
                continue;
            home[a] = plane[k];
            used += d * d;
            fix[i] |= (uint8_t)(1u << a);
        }
    push_point(e, i, snap, plane, sqrt(fmax(0, r * r - used)), home, fix);
}

typedef struct spot {
    double x[3];
} spot;

static int cmp_spot(const void *pa, const void *pb)
{
    const spot *a = pa, *b = pb;
    for (int k = 0; k < 3; k++)
        if (a->x[k] != b->x[k])
            return a->x[k] < b->x[k] ? -1 : 1;
    return 0;
}

/* Do two points sit at the same place in home? Points that differed only
 * in their depth below a plane would. -1: out of memory. */
static int any_repeat(const dl_engine *e, const double *home)
{
    spot *s = malloc(((size_t)e->n + 1) * sizeof *s);
    if (s == NULL)
        return -1;
    memcpy(s, home, (size_t)e->n * sizeof *s);
    qsort(s, (size_t)e->n, sizeof *s, cmp_spot);
    int rep = 0;
    for (int32_t k = 1; k < e->n && !rep; k++)
        rep = cmp_spot(&s[k - 1], &s[k]) == 0;
    free(s);
    return rep;
}

/* Snaps the points near the sides in snap into home (3n) and e->fix (which
 * holds what pinning found). 1: some point moved onto a plane; 0: none did,
 * or two would coincide (then e->fix may hold partial bits); -1: oom. */
static int snap_sides(dl_engine *e, unsigned snap, const double ext[6],
                      double *home)
{
    double plane[6];
    place_planes(e, snap, ext, plane);
    for (int a = 0; a < 3; a++)
        if (plane[2 * a] >= plane[2 * a + 1])
            snap &= ~(3u << 2 * a); /* a slab thinner than two balls */
    memcpy(home, e->orig, (size_t)e->n * 3 * sizeof *home);
    int moved = 0;
    for (int32_t i = 0; i < e->n; i++) {
        snap_point(e, i, snap, plane, home + 3 * (size_t)i, e->fix);
        moved |= memcmp(home + 3 * (size_t)i, e->orig + 3 * (size_t)i,
                        3 * sizeof *home) != 0;
    }
    int rep = moved ? any_repeat(e, home) : 0;
    if (rep != 0 || !moved)
        return rep < 0 ? -1 : 0;
    for (int k = 0; k < 6; k++)
        if (snap >> k & 1u) {
            if (k % 2 == 0)
                e->lo[k / 2] = plane[k];
            else
                e->hi[k / 2] = plane[k];
        }
    return 1;
}

/* e->fix NULL when no point is pinned. */
static void drop_empty_fix(dl_engine *e)
{
    for (int32_t i = 0; i < e->n; i++)
        if (e->fix[i] != 0)
            return;
    free(e->fix);
    e->fix = NULL;
}

int dl_box_faces(dl_engine *e)
{
    int32_t npinned = 0;
    e->fix = malloc((size_t)e->n + 1);
    if (e->fix == NULL)
        return DL_ENOMEM;
    int rc = dl_space_hull_axes(&e->sp, e->fix, &npinned);
    if (rc != DL_OK)
        return rc;
    double ext[6];
    bounding_box(e, e->lo, e->hi);
    for (int a = 0; a < 3; a++) {
        ext[2 * a] = e->lo[a];
        ext[2 * a + 1] = e->hi[a];
    }
    unsigned snap =
        e->phi > 0 && e->opt->snap_box ? 63u & ~flat_sides(e, ext) : 0;
    if (snap == 0) {
        drop_empty_fix(e);
        return DL_OK;
    }
    double *home = malloc((size_t)e->n * 3 * sizeof *home);
    uint8_t *pinned = malloc((size_t)e->n + 1);
    if (home == NULL || pinned == NULL) {
        free(home);
        free(pinned);
        return DL_ENOMEM;
    }
    memcpy(pinned, e->fix, (size_t)e->n);
    int got = snap_sides(e, snap, ext, home);
    if (got == 1) {
        e->home = home;
        memcpy(e->cur, home, (size_t)e->n * 3 * sizeof *e->cur);
    } else {
        free(home);
        memcpy(e->fix, pinned, (size_t)e->n); /* as pinning left it */
    }
    free(pinned);
    if (got < 0)
        return DL_ENOMEM;
    drop_empty_fix(e);
    return DL_OK;
}
