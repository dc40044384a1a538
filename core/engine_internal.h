/* engine_internal.h: state shared by the engine's phases (clean.c drives
 * them: nn, pass, repair, peel). Not part of the public contract. */
#ifndef DL_ENGINE_INTERNAL_H
#define DL_ENGINE_INTERNAL_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "clean.h"
#include "parallel.h"
#include "space.h"

typedef struct dl_engine {
    const dl_options *opt;
    int32_t n;
    const double *orig;   /* 3n original positions (the caller's) */
    double *cur;          /* 3n current positions */
    double *nn;           /* n: N(p), nearest-neighbour distance, original */
    double phi;           /* max impact */
    int threads;
    double t_start;       /* wall clock at the start, seconds */
    dl_space sp;          /* the triangulation of cur */
    int32_t repair_rounds, repair_moves, repair_pairs;
    const char *repair_stop; /* see dl_result */
    double repair_worst;  /* the worst of the tets the repair kept to (not
                             the skin's, nor those it handed to peeling);
                             0 when it did not run */
    uint8_t *skin;        /* bounded: per vertex, in the skin (repair.c);
                             the repair leaves it to peeling */
    int skin_hull;        /* every hull face grows skin, box faces too (the
                             repair's climb with snapped faces) */
    uint8_t *fix;         /* bounded, or NULL: per point, bit a set when
                             coordinate a must not change (a point on
                             axis-aligned faces of the hull stays on them) */
    double lo[3], hi[3];  /* with fix: the box no point may leave (the
                             input's bounding box, or the planes that
                             box.c snapped points onto) */
    double *home;         /* bounded, or NULL: 3n, the centre of each
                             point's candidates: its original position,
                             moved onto the box planes it was snapped to */
    dl_err *err;
} dl_engine;

/* Radius of p's impact ball for candidates: phi N(p), shrunk so that
 * rounding in p + offset never lands past the bound. The offset's own
 * rounding is relative to it (1e-9 covers it many times over); p + offset
 * rounds each coordinate by up to 2^-52 of its size, which is relative to
 * p's distance from the origin, not to N(p): a jittered set offset by
 * 10^6 broke the bound by 1.6e-8 relative. The larger of the two margins
 * covers both, as each is twice what it must cover, and at unit scale it
 * is the first, as it always was. */
static inline double dl_engine_ball(const dl_engine *e, int32_t p)
{
    const double *x = e->orig + 3 * (size_t)p;
    double r = e->phi * e->nn[p];
    double size = fmax(fabs(x[0]), fmax(fabs(x[1]), fabs(x[2])));
    double margin = 0x1p-50 * (size + r);
    if (margin <= 1e-9 * r)
        return r * (1.0 - 1e-9);
    return r > margin ? r - margin : 0;
}

/* Where p's candidates are centred: its original position, or where box.c
 * snapped it. */
static inline const double *dl_engine_home(const dl_engine *e, int32_t p)
{
    return (e->home != NULL ? e->home : e->orig) + 3 * (size_t)p;
}

/* How far p's candidates may reach from its home: its ball, less the way
 * from its original position to its home. Along pinned coordinates (a
 * snap) that way is at right angles to every candidate offset, which keeps
 * them, so it takes its share in squares; along the others (a push away
 * from a face) it takes it in full. */
static inline double dl_engine_reach(const dl_engine *e, int32_t p)
{
    double r = dl_engine_ball(e, p);
    if (e->home == NULL)
        return r;
    const double *x = e->orig + 3 * (size_t)p, *h = e->home + 3 * (size_t)p;
    unsigned fix = e->fix != NULL ? e->fix[p] : 0;
    double pinned = 0, loose = 0;
    for (int a = 0; a < 3; a++) {
        double d = (h[a] - x[a]) * (h[a] - x[a]);
        if (fix >> a & 1u)
            pinned += d;
        else
            loose += d;
    }
    if (pinned == 0 && loose == 0)
        return r;
    return fmax(0, sqrt(fmax(0, r * r - pinned)) - sqrt(loose));
}

/* Candidate for point i: its home (its ORIGINAL position, unless snapped)
 * plus reach times the offset
 * u turned by rot, keeping the coordinates that e->fix pins. Keeping them
 * exactly (not projecting onto a plane, which would round) is what keeps a
 * flat face of a box-shaped set flat. */
static inline void dl_engine_candidate(const dl_engine *e, int32_t i,
                                       const double rot[9], const double u[3],
                                       double x[3])
{
    const double *p = dl_engine_home(e, i);
    double reach = dl_engine_reach(e, i);
    unsigned fix = e->fix != NULL ? e->fix[i] : 0;
    for (int a = 0; a < 3; a++)
        x[a] = (fix >> a & 1u)
                   ? p[a]
                   : p[a] + reach * (rot[3 * a] * u[0] + rot[3 * a + 1] * u[1] +
                                     rot[3 * a + 2] * u[2]);
}

/* May a point move to x? Periodic points stay in the cell [0, box), as the
 * input contract says, so that the output is valid input and no position
 * has to be wrapped (wrapping x + box would round). Bounded sets with
 * pinned points (box-shaped ones) stay in their bounding box, so that a
 * point near an edge of a face does not step past it. */
static inline int dl_engine_admissible(const dl_engine *e, const double *x)
{
    if (!e->sp.periodic) {
        for (int j = 0; e->fix != NULL && j < 3; j++)
            if (!(x[j] >= e->lo[j] && x[j] <= e->hi[j]))
                return 0;
        return 1;
    }
    for (int j = 0; j < 3; j++)
        if (!(x[j] >= 0 && x[j] < e->sp.box[j]))
            return 0;
    return 1;
}

/* Wall clock, seconds (monotonic). */
double dl_engine_now(void);

/* Position of vertex v of the space under the positions pos (3n):
 * pos[orig(v)] plus v's periodic offset. */
void dl_engine_vertex_pos(const dl_engine *e, const double *pos, int32_t v,
                          double out[3]);

/* N(p) for every original point, from the edges of e->sp (the nearest
 * neighbour is always a Delaunay neighbour). [fails: none] */
void dl_engine_nn(dl_engine *e);

/* Bounded sets: pins the points on sides of the bounding box that are
 * faces of the hull already, and with opt->snap_box snaps the points
 * within reach of each other side onto a plane there (box.c). Sets e->fix, e->lo, e->hi and,
 * when it snapped, e->home and e->cur. [fails: oom] */
int dl_box_faces(dl_engine *e);

/* The paper's pass (Section 5): moves every point, colour class by colour
 * class, to the candidate in its impact ball farthest from the forbidden
 * tori of the triangles around it. Writes e->cur. [fails: oom] */
int dl_pass_run(dl_engine *e);

/* The pass's colour classes: col[p] for the n points of e->sp, greedy in
 * index order over the graph "within two edges" (no two points of a class
 * share a tet or a neighbour), *ncol classes. stars: the pass's list of
 * the tets around each point (perturb.c), or NULL to make one.
 * [fails: oom] */
typedef struct dl_stars dl_stars;
int dl_pass_colour(const dl_engine *e, const dl_stars *stars, int32_t *col,
                   int32_t *ncol);

/* Repair: re-moves vertices of the worst tets, scoring each candidate by the
 * exact Delaunay change it causes; accepts only improvements. Works on e->sp
 * and keeps e->cur in step. [fails: oom|internal] */
int dl_repair_run(dl_engine *e);

/* Without a target, a worst tet this good ends the repair (and an input
 * already this good is returned as it is): well-spaced sets would otherwise
 * creep on by tenths of a degree until the time limit (a 1k-point
 * Poisson-disk set: 36 degrees after 60 s, against 31 in under 3 s), and
 * 30 degrees is far beyond any sliver bar. */
#define DL_REPAIR_CEILING 30.0

/* Where no target says otherwise, a tet below this many degrees counts as
 * a sliver (the bar): the skin of a bounded set is made of such
 * tets and left to peeling (repair.c), peeling's bar is at least this
 * (peel.c), and a repair whose worst tet is below it gives a stall more
 * rounds before it stops (repair.c). */
#define DL_SLIVER_DIHEDRAL 18.0

/* What peeling takes. */
typedef struct dl_peel_rules {
    double bar;          /* a tet below it is bad; <= 0: the default bar */
    double floor;        /* the bar, default or not, is at least this */
    int far_shields;     /* snapped box faces: bad tets two good tets from
                          * the boundary go too, with those tets */
    const uint8_t *skin; /* vertices that count as boundary from the start
                          * (may be NULL) */
} dl_peel_rules;

/* Peeling (bounded sets): removes the bad tets at the boundary, and those
 * that the removal exposes, until none is left; skip[slot] marks them.
 * The default bar: the worst tet away from the boundary, raised to
 * DL_SLIVER_DIHEDRAL or the worst tet with no boundary vertex, whichever is
 * lower (found on threads threads). [fails: oom] */
int dl_peel(const dl_space *s, const dl_peel_rules *rules, int threads,
            uint8_t *skip, int32_t *npeeled);

/* Candidate offsets in the unit ball, shared by pass and repair: K points,
 * the first being the origin, sorted by radius. */
#define DL_NCAND 64
void dl_candidates(double cand[DL_NCAND][3]);

/* A deterministic rotation of the candidate set for point i (so candidate
 * sets of neighbouring points are not aligned). */
void dl_candidate_rotation(uint64_t seed, int32_t i, double rot[9]);

#endif
