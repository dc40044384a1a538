/* repair.c: after the pass, re-move vertices of the worst tets.
 * A candidate move of p is scored by the exact Delaunay change it causes: it
 * is applied inside a transaction (remove p, re-insert at p', for p and its
 * periodic copies), and the worst min dihedral over every tet it created is
 * compared with the worst over every tet it destroyed, including the ones
 * that filled the hole p left and those p' then conflicted with. Only moves
 * that raise that local minimum are kept, so the global minimum never goes
 * down. Candidates lie in the ball of radius phi N(p) around p's ORIGINAL
 * position, so repeated moves never drift past the impact bound; they are
 * tried farthest first from the tori of the triangles around the hole p
 * left (the pass's forbidden regions), as a move stops at the first
 * candidate that reaches its aim. When no
 * single move helps any more, the worst tets try pairs of their vertices
 * moved together, scored the same way (at 100k points that lifted the
 * stalled worst tet by about 2 degrees).
 *
 * In parallel: space is cut into blocks a few spacings wide, coloured by the
 * parity of their grid coordinates. The blocks of one colour are repaired
 * at once, each thread in its own copy of the triangulation, and a move may
 * only change tets whose vertices all lie in its block's zone (the block
 * grown by half its width on every side). The zones of one colour are
 * disjoint, so what a block does depends on nothing another block of its
 * colour does, and the result is the same whatever the thread count. After
 * each colour every copy replays the moves the others made: it takes over
 * the tets a move killed and made, named by their vertices
 * (dl_space_replay), which costs a fraction of making the move again; it
 * makes the move again only where the copies differ, in tets no zone
 * guards (the hull's, the outer copies'). Odd rounds shift the grid by half
 * a block, so no tet stays on the edge of a zone. Tet slots differ between
 * copies, so nothing depends on them: tets are named by their vertices. */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "engine_internal.h"
#include "torus.h"

#define REPAIR_CAND 32   /* candidates tried per vertex per attempt, every
                          * DL_NCAND / REPAIR_CAND-th of the set (the value
                          * was 24, which the division rounded to the same
                          * step); 16, 12 and 63 were slower (BENCHMARKS.md,
                          * run 21) */
#define REPAIR_ROUNDS 1000
#define REPAIR_STEP 3.0  /* degrees above the worst tet, without target */
#define REPAIR_PATIENCE 5 /* rounds without progress before giving up */
#define REPAIR_PATIENCE_SLIVER 20 /* the same while the worst tet is below
                           * DL_SLIVER_DIHEDRAL: a tet stuck there in the
                           * outer layer of a bounded set can need 18
                           * stalled rounds (36 candidate rotations per
                           * point) before it gives way (an unseen 30k
                           * jittered set: 14.83 -> 18.28 degrees, 2.4 ->
                           * 5.0 s); past it, the remaining stalls only
                           * polish, and would cost time for nothing */
#define REPAIR_PATIENCE_FACES 2 /* with snapped faces and no target, once
                           * the worst tet is past the bar: it is then one the rounds at
                           * the bar just lifted there, at a face, and the
                           * rounds after it polish nothing (a 2000-point
                           * jittered cube: 7 stalled rounds at 18.009
                           * degrees, half the run) */
#define REPAIR_LOSE 1     /* with snapped faces, stalled rounds before the
                           * tets peeling would take are handed to it when
                           * they are at most REPAIR_HAND_SHARE of all (a
                           * 100k jittered cube: 1.2% at the first stall,
                           * the second comes 45 s later) */
#define REPAIR_HAND_SHARE 0.02
#define REPAIR_LOSE_LATE 2 /* and when they are at most REPAIR_LATE_SHARE
                           * after this many (a 10k jittered cube: 3.3% at
                           * the first stall, 2.7% at the second) */
#define REPAIR_LATE_SHARE 0.029 /* under the 3% that issue 2 allows */
#define REPAIR_LOSE_LAST 3 /* and however many they are after this many
                           * (an unseen 10k jittered cube: 3.09% peeled
                           * at the second stall, 2.85% at the third, in
                           * 1.6 times the time) */
#define REPAIR_LOSE_ANY REPAIR_PATIENCE_SLIVER /* stalled rounds before the
                           * stuck tets out of peeling's reach are given up
                           * (which leaves them in the mesh) rather than
                           * the repair stopping: rounds over a few stuck
                           * tets are cheap, and they often give way late
                           * (after 3, an unseen 100k jittered cube kept a
                           * tet of 16.59 degrees) */
#define REPAIR_GAIN 0.1  /* progress: the worst rises this many degrees */
#define REPAIR_SHRINK 0.2 /* or the shortfall below thr falls by this */
#define REPAIR_BLOCK 4.0 /* block width, in mean point spacings */
#define PAIR_STEP 2       /* pair moves: every other candidate of each */
#define PAIR_EFFORT 2     /* in rounds of at least this effort */
#define PAIR_BAND 0.5     /* for tets this close to the worst, degrees */
#define PAIR_BELOW 25.0   /* without a target, while the worst is below this:
                           * past it no sliver is left, and pairs would only
                           * polish, at their high price (a 1000-point
                           * periodic set went from 18 s to the time limit) */
#define LOST_Q 91.0      /* cached quality of a tet handed to peeling: no
                          * move may destroy it (90 and up: not the
                          * repair's) */
#define REPAIR_CIRCLES 256 /* a hole with more circles near its point keeps
                          * the candidates in their own order */
#define REPAIR_COPIES 4  /* at most this many threads, each with a copy of
                          * the triangulation (300 MB at 1M points) */

/* The blocks: nb[a] per axis of width w[a] from lo[a]; periodic grids
 * wrap around len[a] (with an even nb, so parity colours match across the
 * wrap). A round's grid is shifted by shift blocks (0 or 1/2). */
typedef struct grid {
    int periodic;
    int32_t nb[3];
    double lo[3], w[3], len[3];
    double in_lo[3], in_hi[3]; /* bounded: a box no point can leave */
} grid;

/* A committed move as the other copies replay it: the points it moved and
 * where, the tets it killed (vertices ascending) and those it made (in slot
 * order, with their quality), kept in the worker's tuple and quality logs
 * from tup and q on. */
typedef struct patch {
    int npts;
    int32_t pts[DL_REPLAY_POINTS];
    double x[DL_REPLAY_POINTS][3];
    int32_t tup, nk, nc, q;
} patch;

/* One thread's state: its copy of the triangulation (worker 0 works on the
 * engine's own) and what it did. */
typedef struct worker {
    dl_space sp;
    double *q;       /* per tet slot of sp: min dihedral of kept tets, else 90 */
    int32_t qcap;
    patch *log;      /* moves made in the current colour, for the others */
    int32_t nlog, caplog;
    int32_t *tup;    /* their tets, 4 vertices each */
    int32_t ntup, captup;
    double *tq;      /* the quality of the tets they made */
    int32_t ntq, captq;
    int32_t *made;   /* replay: the slots of a move's new tets */
    int32_t capmade;
    int32_t moves;   /* moves made in the current round */
    int32_t pairs;   /* of which pair moves */
    int zone_hit;    /* a candidate of the current tet was outside its zone */
    int32_t *late;   /* tets that only their zone kept from moving */
    int32_t nlate, caplate;
    double hole_lo;  /* at a move's savepoint: the worst tet it destroyed */
    struct hole_tet {
        int32_t slot;
        double q;
    } *hole;         /* and the live tets it created so far, with quality */
    int32_t nhole, caphole;
    int32_t killer;  /* the face (4s+i) whose new tet ruled out the last
                      * probed candidate of this move, or -1 */
    int err;
} worker;

typedef struct bad {
    double q;
    int32_t v[4];    /* vertices, ascending */
    int32_t block;
    int colour;
    int tier;        /* REPAIR_STEP-wide quality layer above the floor */
} bad;

typedef struct repair {
    dl_engine *e;
    worker *w;
    int nw;
    double cand[DL_NCAND][3];
    int32_t round;
    grid g;
    double shift;    /* this round's grid shift, in blocks */
    double thr;
    double floor;    /* the worst tet when the round began */
    int effort;
    bad *b;          /* this round's bad tets, by tier, colour, block,
                      * quality */
    int32_t nbad;
    int32_t *runs;   /* a colour's blocks: runs[k]..runs[k+1] in b */
    int32_t nruns;
    atomic_int next; /* next run to take */
    uint32_t epoch;  /* counts the colours and sweeps */
    uint32_t *moved; /* per point: epoch << 3 | worker, of its last move */
    int32_t *nbad_at; /* per point: how many of the round's bad tets it is a
                       * vertex of; NULL where most_bad_first is off */
    int32_t nlost;   /* bounded: tets given up to peeling */
    double *climb_pos; /* snapped faces: the positions when the climb
                        * ended (3n), its skin and the worst tet outside
                        * that skin */
    uint8_t *climb_skin;
    double climb_worst;
} repair;

/* ---------- blocks and zones ---------- */

static int32_t axis_blocks(const repair *r, int a)
{
    return r->g.nb[a] + (!r->g.periodic && r->shift > 0);
}

static int32_t axis_block(const repair *r, int a, double c)
{
    const grid *g = &r->g;
    double f = floor((c - g->lo[a]) / g->w[a] + r->shift);
    int32_t n = axis_blocks(r, a);
    if (g->periodic) {
        f = fmod(f, (double)n);
        return (int32_t)(f < 0 ? f + n : f) % n;
    }
    return f < 0 ? 0 : f >= n ? n - 1 : (int32_t)f;
}

/* Does the ball of radius rad around c stay, along axis a, inside the zone
 * of block k? With a slack of 1e-9 of a block, so that rounding in the
 * circumball cannot decide. */
static int axis_ball_in_zone(const repair *r, int a, int32_t k, double c,
                             double rad)
{
    const grid *g = &r->g;
    double w = g->w[a], slack = 1e-9 * w;
    if (g->periodic) {
        if (g->nb[a] <= 2)
            return 1; /* the zone is the whole circle */
        double d = c - (g->lo[a] + (k - r->shift + 0.5) * w);
        d -= g->len[a] * floor(d / g->len[a] + 0.5);
        return d - rad >= -w + slack && d + rad < w - slack;
    }
    if (k > 0 && c - rad < g->lo[a] + (k - r->shift - 0.5) * w + slack)
        return 0;
    return k == axis_blocks(r, a) - 1 ||
           c + rad < g->lo[a] + (k - r->shift + 1.5) * w - slack;
}

static void block_coords(const repair *r, int32_t block, int32_t k[3])
{
    int32_t ny = axis_blocks(r, 1), nz = axis_blocks(r, 2);
    k[2] = block % nz;
    k[1] = block / nz % ny;
    k[0] = block / nz / ny;
}

/* The zone of the sequential sweep at the end of each round. */
static const int32_t EVERYWHERE[3] = {-1, -1, -1};

/* A bounded set's points never leave g->in_lo..in_hi, so only the part of
 * a circumball inside that box can ever hold one. Near a face of the set
 * the flat tets have vast circumballs that reach past every zone, though
 * little of them lies inside the box: without this, most moves at a
 * snapped face failed their zone and waited for the serial sweep. Narrows
 * the ball (c, r2) to the box: on return, c[a] and rad[a] span, along each
 * axis a, the part of the ball within the box (conservatively, with a
 * slack for the rounding of the centre). 0 if nothing is left. */
static int clip_ball(const grid *g, double c[3], double r2, double rad[3])
{
    double d2[3], r = sqrt(r2);
    for (int a = 0; a < 3; a++) {
        double slack = 1e-9 * (r + g->w[a]);
        double d = fmax(g->in_lo[a] - c[a], c[a] - g->in_hi[a]) - slack;
        d2[a] = d > 0 ? d * d : 0;
    }
    for (int a = 0; a < 3; a++) {
        double left = r2 - d2[(a + 1) % 3] - d2[(a + 2) % 3];
        if (!(left >= 0))
            return 0;
        double lo = fmax(c[a] - sqrt(left), g->in_lo[a]);
        double hi = fmin(c[a] + sqrt(left), g->in_hi[a]);
        if (!(lo <= hi))
            return 0;
        c[a] = 0.5 * (lo + hi);
        rad[a] = 0.5 * (hi - lo);
    }
    return 1;
}

/* Is the circumball of tet v inside zone k? Tets that are not kept (the
 * hull's, and the outer copies' of a periodic set) do not count: no score
 * reads them, and the kept tets alone are the same in every copy. */
static int ball_in_zone(const repair *r, const dl_space *s,
                        const int32_t k[3], const int32_t *v)
{
    if (k[0] < 0)
        return 1;
    int orig = !s->periodic;
    for (int m = 0; m < 4; m++) {
        if (v[m] < 0)
            return 1;
        orig |= v[m] < s->n;
    }
    double c[3], r2;
    if (!orig)
        return 1;
    if (!dl_space_circumball(s, v, c, &r2))
        return 0;
    double rad[3];
    if (s->periodic)
        rad[0] = rad[1] = rad[2] = sqrt(r2);
    else if (!clip_ball(&r->g, c, r2, rad))
        return 0;
    return axis_ball_in_zone(r, 0, k[0], c[0], rad[0]) &&
           axis_ball_in_zone(r, 1, k[1], c[1], rad[1]) &&
           axis_ball_in_zone(r, 2, k[2], c[2], rad[2]);
}

/* Does the open transaction stay inside zone k: the circumballs of the
 * pre-existing tets it killed since the from-th kill, and of the tets it
 * created and kept alive? A change confined so cannot meet the changes of
 * another zone of the colour: one of their tets would have to lie in both
 * zones. */
static int tx_in_zone(const repair *r, const worker *w, const int32_t k[3],
                      int32_t from, int created)
{
    const dl_tri *t = w->sp.tri;
    if (k[0] < 0)
        return 1;
    for (int32_t j = from; j < dl_tri_nkilled(t); j++) {
        const int32_t *v = dl_tri_killed_tet(t, j);
        if (v != NULL && !ball_in_zone(r, &w->sp, k, v))
            return 0;
    }
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    for (int32_t j = 0; created && j < dl_tri_ncreated(t); j++)
        if (tv[4 * (size_t)c[j]] != DL_DEAD &&
            !ball_in_zone(r, &w->sp, k, tv + 4 * (size_t)c[j]))
            return 0;
    return 1;
}

/* Along axis a, where a bounded set's points can be: within their balls,
 * and in the box that pinned faces keep them in. */
static void in_box(const dl_engine *e, int a, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int32_t i = 0; i < e->n; i++) {
        double x = e->orig[3 * (size_t)i + a], b = e->phi * e->nn[i];
        *lo = fmin(*lo, x - b);
        *hi = fmax(*hi, x + b);
    }
    if (e->fix != NULL) {
        *lo = fmax(*lo, e->lo[a]);
        *hi = fmin(*hi, e->hi[a]);
    }
}

static void grid_init(repair *r)
{
    const dl_engine *e = r->e;
    grid *g = &r->g;
    g->periodic = e->sp.periodic;
    double vol = 1;
    for (int a = 0; a < 3; a++) {
        if (g->periodic) {
            g->lo[a] = 0;
            g->len[a] = e->sp.box[a];
        } else {
            double lo = e->cur[a], hi = e->cur[a];
            for (int32_t i = 1; i < e->n; i++) {
                double c = e->cur[3 * (size_t)i + a];
                lo = c < lo ? c : lo;
                hi = c > hi ? c : hi;
            }
            g->lo[a] = lo;
            g->len[a] = hi > lo ? hi - lo : 1;
            in_box(e, a, &g->in_lo[a], &g->in_hi[a]);
        }
        vol *= g->len[a];
    }
    double width = REPAIR_BLOCK * cbrt(vol / (e->n > 0 ? e->n : 1));
    for (int a = 0; a < 3; a++) {
        double f = floor(g->len[a] / width);
        int32_t nb = f < 1 ? 1 : f > 1024 ? 1024 : (int32_t)f;
        if (g->periodic && nb > 1)
            nb &= ~1;
        g->nb[a] = nb;
        g->w[a] = g->len[a] / nb;
    }
}

/* ---------- the skin of bounded sets ---------- */

/* Bounded sets have a skin: between the convex hull and the outer layer of
 * points lie flat tets whose vertices are nearly coplanar points of that
 * layer. Moves of phi N(p) cannot unflatten a whole layer, so the repair
 * leaves the skin to peeling instead of spending its time limit there. The
 * skin is found once, when the repair starts: the bad tets reachable from
 * the hull through bad tets; a tet counts as skin when it has a hull face or
 * all four of its vertices are skin vertices. */

/* Can hull face f (its vertices; the tet beyond it is infinite) grow skin?
 * On a box face whose points are pinned to it (e->fix: the three share a
 * pinned axis) no skin grows: those tets are the repair's. Facets across
 * an edge of the box (points pinned to different faces) grow skin as any
 * tilted facet does. */
static int skin_face(const dl_engine *e, const int32_t f[3])
{
    return e->skin_hull || e->fix == NULL ||
           (e->fix[f[0]] & e->fix[f[1]] & e->fix[f[2]]) == 0;
}

static int infinite(const int32_t *v)
{
    return v[0] == DL_VINF || v[1] == DL_VINF || v[2] == DL_VINF ||
           v[3] == DL_VINF;
}

/* Has tet t a hull face that can grow skin? */
static int hull_face(const dl_engine *e, const dl_space *s, int32_t t)
{
    const int32_t *tv = dl_tri_tets(s->tri), *nb = dl_tri_nbrs(s->tri);
    const int32_t *v = tv + 4 * (size_t)t;
    for (int i = 0; i < 4; i++) {
        int32_t f[3] = {v[DL_FACE[i][0]], v[DL_FACE[i][1]], v[DL_FACE[i][2]]};
        if (infinite(tv + (nb[4 * (size_t)t + i] & ~3)) && skin_face(e, f))
            return 1;
    }
    return 0;
}

static int in_skin(const dl_engine *e, const dl_space *s, int32_t t)
{
    if (hull_face(e, s, t))
        return 1;
    const int32_t *v = dl_tri_tets(s->tri) + 4 * (size_t)t;
    return e->skin[v[0]] && e->skin[v[1]] && e->skin[v[2]] && e->skin[v[3]];
}

static double slot_quality(const dl_engine *e, const dl_space *s, int32_t t)
{
    if (!dl_space_kept(s, t) || (e->skin != NULL && in_skin(e, s, t)))
        return 90.0;
    return dl_space_min_dihedral(s, t);
}

/* Would the tet an insertion creates on face f (4s+i), with apex at `at`,
 * be no better than bar (its slot_quality, when the probe's cavity is
 * finite: the new tet is then finite too, and its one face that can lie
 * on the hull is f)? s2 = sin^2(bar) for the filter that decides most
 * faces without measuring them (0: none): 89% of them at 100k jittered
 * periodic points and target 18 (5.43M of 6.08M), which took 4% off the
 * repair at 1M points, for the same moves. */
static int new_tet_loses(const dl_engine *e, const dl_space *s, int32_t f,
                         int32_t apex, const double at[3], double bar,
                         double s2)
{
    const int32_t *tv = dl_tri_tets(s->tri), *nb = dl_tri_nbrs(s->tri);
    const int32_t *sv = tv + (f & ~3), *face = DL_FACE[f & 3];
    int32_t v[4] = {sv[face[0]], sv[face[1]], sv[face[2]], apex};
    if (s->periodic && v[0] >= s->n && v[1] >= s->n && v[2] >= s->n &&
        apex >= s->n)
        return 90.0 <= bar; /* not kept */
    if (e->skin != NULL &&
        ((e->skin[v[0]] && e->skin[v[1]] && e->skin[v[2]] && e->skin[apex]) ||
         (infinite(tv + (nb[f] & ~3)) && skin_face(e, v))))
        return 90.0 <= bar;
    if (dl_space_dihedrals_clear(s, v, apex, at, s2))
        return 0;
    return dl_space_min_dihedral_of(s, v, apex, at) <= bar;
}

static int mark_skin(dl_engine *e, double thr)
{
    const dl_space *sp = &e->sp;
    const dl_tri *t = sp->tri;
    if (sp->periodic)
        return DL_OK;
    int32_t ns = dl_tri_nslots(t);
    e->skin = calloc((size_t)dl_tri_npoints(t) + 1, 1);
    uint8_t *seen = calloc((size_t)ns + 1, 1);
    int32_t *stack = malloc(((size_t)ns + 1) * sizeof *stack);
    if (e->skin == NULL || seen == NULL || stack == NULL) {
        free(seen);
        free(stack);
        return DL_ENOMEM;
    }
    const int32_t *tv = dl_tri_tets(t), *nb = dl_tri_nbrs(t);
    int32_t top = 0;
    for (int32_t s = 0; s < ns; s++)
        if (dl_space_kept(sp, s) && hull_face(e, sp, s)) {
            seen[s] = 1;
            stack[top++] = s;
        }
    while (top > 0) {
        int32_t s = stack[--top];
        if (!hull_face(e, sp, s) && dl_space_min_dihedral(sp, s) >= thr)
            continue;
        for (int i = 0; i < 4; i++) {
            int32_t v = tv[4 * (size_t)s + i], m = nb[4 * (size_t)s + i] >> 2;
            e->skin[v] = 1;
            if (!seen[m] && dl_space_kept(sp, m)) {
                seen[m] = 1;
                stack[top++] = m;
            }
        }
    }
    free(seen);
    free(stack);
    return DL_OK;
}

/* ---------- scoring and moving one point ---------- */

static int grow_cache(worker *w)
{
    int32_t ns = dl_tri_nslots(w->sp.tri);
    if (ns <= w->qcap)
        return DL_OK;
    int32_t cap = ns + ns / 2 + 16;
    double *q = dl_big_realloc(w->q, (size_t)cap * sizeof *q);
    if (q == NULL)
        return DL_ENOMEM;
    w->q = q;
    w->qcap = cap;
    return DL_OK;
}

/* The worst of the tets the open transaction killed that existed before
 * it (the quality they had, as cached), or LOST_Q when it killed a tet
 * handed to peeling: no candidate can beat that. */
static double killed_min(const worker *w)
{
    const dl_tri *t = w->sp.tri;
    double lo = 90;
    for (int32_t k = 0; k < dl_tri_nkilled(t); k++)
        if (dl_tri_killed_tet(t, k) != NULL) {
            double q = w->q[dl_tri_killed_slot(t, k)];
            if (q >= LOST_Q)
                return LOST_Q;
            lo = fmin(lo, q);
        }
    return lo;
}

/* Worst quality among the tets the open transaction destroyed (only those
 * that existed before it: their cached quality is valid) and among those it
 * created and kept alive. The second stops at the first created tet no
 * better than bar or than the first (the candidate has lost by then), so
 * most losing candidates cost a few quality evaluations, not all. */
static void tx_score(const repair *r, const worker *w, double bar,
                     double *old_min, double *new_min)
{
    const dl_tri *t = w->sp.tri;
    const int32_t *tv = dl_tri_tets(t);
    double lo = killed_min(w), hi = 90;
    bar = fmax(bar, lo + 1e-9);
    const int32_t *c = dl_tri_created(t);
    for (int32_t k = 0; k < dl_tri_ncreated(t) && hi > bar; k++)
        if (tv[4 * (size_t)c[k]] != DL_DEAD) {
            double q = slot_quality(r->e, &w->sp, c[k]);
            if (q < hi)
                hi = q;
        }
    *old_min = lo;
    *new_min = hi;
}

/* Array a, of *cap elements of size elem, with room for elements up to n:
 * a itself, or a larger copy (*cap updated); NULL, leaving a as it is, when
 * memory runs out. */
static void *room(void *a, int32_t *cap, int32_t n, size_t elem)
{
    if (n < *cap)
        return a;
    int32_t c = *cap > 0 ? 2 * *cap : 64;
    while (c <= n)
        c *= 2;
    void *b = realloc(a, (size_t)c * elem);
    if (b != NULL)
        *cap = c;
    return b;
}

/* Room in w's logs for one more move of nk + nc tets. */
static int log_room(worker *w, int32_t nk, int32_t nc)
{
    patch *l = room(w->log, &w->caplog, w->nlog, sizeof *l);
    if (l != NULL)
        w->log = l;
    int32_t *t = room(w->tup, &w->captup, 4 * (w->ntup + nk + nc),
                      sizeof *t);
    if (t != NULL)
        w->tup = t;
    double *q = room(w->tq, &w->captq, w->ntq + nc, sizeof *q);
    if (q != NULL)
        w->tq = q;
    return l != NULL && t != NULL && q != NULL ? DL_OK : DL_ENOMEM;
}

/* Caches the quality of the tets the open transaction made and keeps
 * alive; returns their count. */
static int32_t cache_made(const dl_engine *e, worker *w)
{
    const dl_tri *t = w->sp.tri;
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    int32_t nc = 0;
    for (int32_t k = 0; k < dl_tri_ncreated(t); k++)
        if (tv[4 * (size_t)c[k]] != DL_DEAD) {
            w->q[c[k]] = slot_quality(e, &w->sp, c[k]);
            nc++;
        }
    return nc;
}

/* The open transaction is a move of pts[0..npts) to xs[3k..]: caches the
 * quality of the tets it made and, when other copies will replay it, logs
 * what it killed and made for them. */
static int record_move(const repair *r, worker *w, int npts,
                       const int32_t *pts, const double *xs)
{
    const dl_tri *t = w->sp.tri;
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    int32_t nc = cache_made(r->e, w), nk = 0;
    if (r->nw == 1)
        return DL_OK;
    for (int k = 0; k < npts; k++)
        r->moved[pts[k]] = r->epoch << 3 | (uint32_t)(w - r->w);
    /* room for every kill: those of tets made in the move are skipped */
    if (log_room(w, dl_tri_nkilled(t), nc) != DL_OK)
        return DL_ENOMEM;
    patch *m = &w->log[w->nlog++];
    m->npts = npts;
    memcpy(m->pts, pts, (size_t)npts * sizeof *pts);
    memcpy(m->x, xs, (size_t)npts * sizeof m->x[0]);
    m->tup = w->ntup;
    m->nc = nc;
    m->q = w->ntq;
    for (int32_t k = 0; k < dl_tri_nkilled(t); k++) {
        const int32_t *v = dl_tri_killed_tet(t, k);
        if (v != NULL) {
            int32_t *u = w->tup + 4 * (size_t)(w->ntup + nk++);
            memcpy(u, v, 4 * sizeof *u);
            dl_tri_sort_tet(u);
        }
    }
    m->nk = nk;
    w->ntup += nk;
    for (int32_t k = 0; k < dl_tri_ncreated(t); k++)
        if (tv[4 * (size_t)c[k]] != DL_DEAD) {
            memcpy(w->tup + 4 * (size_t)w->ntup++, tv + 4 * (size_t)c[k],
                   4 * sizeof *tv);
            w->tq[w->ntq++] = w->q[c[k]];
        }
    return DL_OK;
}

static void clear_log(worker *w)
{
    w->nlog = w->ntup = w->ntq = 0;
}

/* At a move's savepoint, after its removals: what tx_score would find
 * again for every candidate, kept for the probes (the worst pre-existing
 * tet destroyed so far, and the live tets created so far with their
 * quality). */
static int open_hole(const repair *r, worker *w)
{
    const dl_tri *t = w->sp.tri;
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    w->hole_lo = killed_min(w);
    w->nhole = 0;
    w->killer = -1;
    for (int32_t k = 0; k < dl_tri_ncreated(t); k++) {
        if (tv[4 * (size_t)c[k]] == DL_DEAD)
            continue;
        struct hole_tet *h = room(w->hole, &w->caphole, w->nhole, sizeof *h);
        if (h == NULL)
            return DL_ENOMEM;
        w->hole = h;
        w->hole[w->nhole].slot = c[k];
        w->hole[w->nhole++].q = slot_quality(r->e, &w->sp, c[k]);
    }
    return DL_OK;
}

/* When an insertion changes the hull, a new finite tet on face f (4s+i)
 * may also have a hull face through the apex and an edge of f, next to a
 * new infinite tet, which the probe does not build. Its quality is known
 * all the same when no such face could grow skin (on a snapped or box
 * face: the apex and the edge share a pinned axis); a new tet with a
 * vertex at infinity is not kept. 1: new_tet_loses tells it. */
static int skin_known(const dl_engine *e, const dl_space *s, int32_t f,
                      int32_t apex)
{
    const int32_t *sv = dl_tri_tets(s->tri) + (f & ~3), *face = DL_FACE[f & 3];
    int32_t v[3] = {sv[face[0]], sv[face[1]], sv[face[2]]};
    if (v[0] == DL_VINF || v[1] == DL_VINF || v[2] == DL_VINF)
        return 0;
    for (int k = 0; k < 3; k++) {
        int32_t g[3] = {v[k], v[(k + 1) % 3], apex};
        if (skin_face(e, g))
            return 0;
    }
    return 1;
}

/* Would the new tet on probe face f, with apex id at x, be no better
 * than bar (s2 as for new_tet_loses)? With the hull changing, only when
 * its skin is known. */
static int face_loses(const repair *r, const dl_space *s, int hull,
                      int32_t f, int32_t id, const double x[3], double bar,
                      double s2)
{
    return (!hull || skin_known(r->e, s, f, id)) &&
           new_tet_loses(r->e, s, f, id, x, bar, s2);
}

/* Does candidate x for point i lose against best, as tx_score would find
 * if it were inserted? Answered by a probe, which changes nothing: most
 * candidates lose, and building and undoing their tets cost more than
 * finding them. 0 when the probe cannot tell (or x might win): the
 * candidate is then inserted for real, which decides. */
static int probe_loses(const repair *r, worker *w, int32_t i,
                       const double x[3], const int32_t *hints, double best)
{
    dl_space *s = &w->sp;
    const dl_tri *t = s->tri;
    int32_t ids[DL_MAX_COPIES];
    double at[3 * DL_MAX_COPIES];
    int m = dl_space_probe(s, i, x, hints, ids, at);
    if (m <= 0)
        return 0;
    const int32_t *dead, *tv = dl_tri_tets(t);
    int32_t ndead = dl_tri_probe_dead(t, &dead);
    double lo = w->hole_lo;
    int hull = 0; /* the hull changes */
    for (int32_t k = 0; k < ndead; k++) {
        if (infinite(tv + 4 * (size_t)dead[k]))
            hull = 1; /* not kept: its quality does not count */
        else if (!dl_tri_fresh(t, dead[k])) {
            if (w->q[dead[k]] >= LOST_Q)
                return 1; /* it would destroy a tet handed to peeling */
            lo = fmin(lo, w->q[dead[k]]);
        }
    }
    double bar = fmax(best, lo + 1e-9);
    for (int32_t k = 0; k < w->nhole; k++)
        if (w->hole[k].q <= bar && !dl_tri_probe_hit(t, w->hole[k].slot))
            return 1;
    double s2 = dl_clear_bar(bar);
    /* The new tets are tried until one is no better than bar, 13 of them
     * a probe on average (a 100k periodic repair) when in slot order. The
     * candidates of a move lie close together, so the face whose tet
     * ruled out the last one (w->killer) often rules out this one: it
     * goes first. The order changes no answer, only how soon it comes. */
    int32_t nf;
    for (int k = 0; w->killer >= 0 && k < m; k++) {
        const int32_t *f = dl_tri_probe_faces(t, k, &nf);
        for (int32_t j = 0; j < nf; j++)
            if (f[j] == w->killer &&
                face_loses(r, s, hull, f[j], ids[k], at + 3 * k, bar, s2))
                return 1;
    }
    for (int k = 0; k < m; k++) {
        const int32_t *f = dl_tri_probe_faces(t, k, &nf);
        for (int32_t j = 0; j < nf; j++)
            if (f[j] != w->killer &&
                face_loses(r, s, hull, f[j], ids[k], at + 3 * k, bar, s2)) {
                w->killer = f[j];
                return 1;
            }
    }
    return 0;
}

/* Scores candidate x for point i from the savepoint after its removal;
 * keeps it in *best/bx when it improves on what it destroys and on the best
 * so far, and when what it changes lies in zone k (kills from the from-th
 * on are the candidate's). Returns an error code (DL_EGEOM for a
 * refused position). */
static int try_candidate(const repair *r, worker *w, const int32_t k[3],
                         int32_t from, int32_t i, const double x[3],
                         int32_t *hints, double *best, double bx[3])
{
    dl_space *s = &w->sp;
    double lo, hi;
    if (r->e->opt->probe && probe_loses(r, w, i, x, hints, *best))
        return DL_OK;
    int rc = dl_space_insert(s, i, x, hints, NULL);
    if (rc == DL_OK && (rc = grow_cache(w)) == DL_OK) {
        tx_score(r, w, *best, &lo, &hi);
        /* the zone is checked for winners only: a loser changes nothing,
         * and one that loses in one copy loses in all, or leaves its zone */
        if (hi > lo + 1e-9 && hi > *best) {
            if (tx_in_zone(r, w, k, from, 1)) {
                *best = hi;
                memcpy(bx, x, 3 * sizeof *x);
            } else {
                w->zone_hit = 1;
            }
        }
    }
    dl_tri_rollback_to_mark(s->tri);
    return rc;
}

/* After the removals that open a move's transaction (rc their result):
 * when what they killed lies in zone k, sets the savepoint the candidates
 * are tried from (*from: the kills after it are a candidate's) and the
 * hole the probes read. If not, or if something failed, rolls the
 * transaction back, keeping a fatal error in w->err. Returns DL_OK when
 * the candidates may be tried. */
static int open_trials(const repair *r, worker *w, const int32_t k[3],
                       int rc, int32_t *from)
{
    if (rc == DL_OK && !tx_in_zone(r, w, k, 0, 0)) {
        w->zone_hit = 1;
        rc = DL_EGEOM;
    }
    if (rc == DL_OK) {
        dl_tri_mark(w->sp.tri);
        *from = dl_tri_nkilled(w->sp.tri);
        rc = open_hole(r, w);
    }
    if (rc == DL_OK && w->hole_lo >= LOST_Q)
        rc = DL_EGEOM; /* the point is a vertex of a tet peeling takes */
    if (rc != DL_OK) {
        dl_tri_rollback(w->sp.tri);
        if (rc == DL_ENOMEM || rc == DL_EINTERNAL)
            w->err = rc;
    }
    return rc;
}

/* Ends the transaction of a winning move of pts[0..npts) to xs[3k..],
 * re-applied (rc the result): records and commits it, or rolls it back and
 * records the error, as a position that won cannot be refused. Returns 1
 * when committed. */
static int keep_move(const repair *r, worker *w, int rc, int npts,
                     const int32_t *pts, const double *xs)
{
    if (rc == DL_OK)
        rc = grow_cache(w);
    if (rc == DL_OK)
        rc = record_move(r, w, npts, pts, xs);
    if (rc != DL_OK) {
        dl_tri_rollback(w->sp.tri);
        w->err = rc == DL_EGEOM ? DL_EINTERNAL : rc;
        return 0;
    }
    dl_tri_commit(w->sp.tri);
    return 1;
}

/* Is x near home, and not near a periodic copy of it? Within half a box
 * on every axis. The holes a point's copies leave in the margin are not
 * the same in every copy of the triangulation: the outer layer of the
 * margin, which no kept tet reaches, is triangulated as the moves left it,
 * and its flat faces have huge circles, whose tubes reach everywhere. */
static int near_home(const dl_space *s, const double *x, const double *home)
{
    for (int a = 0; s->periodic && a < 3; a++)
        if (!(fabs(x[a] - home[a]) < 0.5 * s->box[a]))
            return 0;
    return 1;
}

/* The circles of the triangles in the hole point i left (its link, and the
 * faces between the tets that fill it) whose tubes reach i's candidates:
 * the forbidden regions of the pass, around the point's new neighbours.
 * Each triangle once. 0 when there are more than cap: the order of the
 * hole's tets differs between copies, and a cut would keep different
 * circles. */
static int hole_circles(const repair *r, const worker *w, int32_t i,
                        dl_circle *out, int cap)
{
    const dl_tri *t = w->sp.tri;
    const int32_t *tv = dl_tri_tets(t), *nb = dl_tri_nbrs(t);
    const double *xyz = dl_tri_xyz(t), *home = dl_engine_home(r->e, i);
    double reach = dl_engine_reach(r->e, i);
    int n = 0;
    for (int32_t k = 0; k < w->nhole; k++) {
        int32_t h = w->hole[k].slot;
        for (int f = 0; f < 4; f++) {
            int32_t o = nb[4 * (size_t)h + f] >> 2;
            if (dl_tri_fresh(t, o) && o < h)
                continue; /* inside the hole: seen from its other tet */
            /* corners by id, so that every copy of the triangulation
             * computes the circle to the same bits */
            int32_t v[3];
            for (int j = 0; j < 3; j++)
                v[j] = tv[4 * (size_t)h + DL_FACE[f][j]];
            dl_tri_sort_face(v);
            if (v[0] < 0)
                continue; /* the infinite vertex */
            const double *p[3];
            int far = 0;
            for (int j = 0; j < 3; j++) {
                p[j] = xyz + 3 * (size_t)v[j];
                far |= !near_home(&w->sp, p[j], home);
            }
            dl_circle c;
            if (far || !dl_circle_of(p[0], p[1], p[2], &c) ||
                !dl_circle_reaches(&c, home, reach))
                continue;
            if (n == cap)
                return 0;
            out[n++] = c;
        }
    }
    return n;
}

/* The admissible candidates of point i under rotation rot (every step-th),
 * written to x in the order they are to be tried: farthest from the
 * circles first, as the pass would rank them, ties in candidate order. A
 * move stops at the first candidate that reaches its aim, so the order
 * picks the winner among those that would: one clear of the tubes, where
 * slivers form, lifts more around it, and the bands climb faster (a 100k
 * jittered periodic set: 19.16 degrees in a 20 s limit instead of 17.78
 * and 18.02, at the same number of moves a second). Returns their
 * number. */
static int order_candidates(const repair *r, int32_t i, const double rot[9],
                            int step, const dl_circle *c, int nc,
                            double x[DL_NCAND][3])
{
    double y[DL_NCAND][3], score[DL_NCAND];
    int by[DL_NCAND], n = 0;
    for (int j = 1; j < DL_NCAND; j += step) {
        dl_engine_candidate(r->e, i, rot, r->cand[j], y[n]);
        if (!dl_engine_admissible(r->e, y[n]))
            continue;
        score[n] = dl_circles_clearance(c, nc, y[n], -INFINITY, NULL);
        /* insertion, after every candidate scoring as high */
        int at = n;
        while (at > 0 && score[by[at - 1]] < score[n]) {
            by[at] = by[at - 1];
            at--;
        }
        by[at] = n++;
    }
    for (int k = 0; k < n; k++)
        memcpy(x[k], y[by[k]], sizeof x[k]);
    return n;
}

/* Not a corner of a box, where every candidate is the point itself. */
static int movable(const dl_engine *e, int32_t i)
{
    return e->fix == NULL || e->fix[i] != 7;
}

/* Tries the candidates of point i within zone k: removes it (and its
 * copies) once, then inserts it at each candidate from that savepoint.
 * Keeps the best if it improves on what it destroys, stopping early at one
 * that reaches thr. effort 0 tries every other candidate under one
 * rotation; effort k > 0 all of them under k rotations, for the tets that
 * resisted. Returns 1 when a move was made. */
static int improve_point(const repair *r, worker *w, const int32_t k[3],
                         int32_t i, double thr, int effort)
{
    dl_space *s = &w->sp;
    const dl_engine *e = r->e;
    int32_t hints[DL_MAX_COPIES];
    double best = -1, bx[3] = {0, 0, 0};
    if (!movable(e, i))
        return 0;
    dl_tri_begin(s->tri);
    int rc = dl_space_remove(s, i, hints, NULL);
    int32_t from;
    if (open_trials(r, w, k, rc, &from) != DL_OK)
        return 0;
    int nrot = effort > 0 ? effort : 1;
    int step = effort > 0 ? 1 : DL_NCAND / REPAIR_CAND;
    dl_circle circ[REPAIR_CIRCLES];
    int nc = hole_circles(r, w, i, circ, REPAIR_CIRCLES);
    for (int rot_k = 0; rot_k < nrot && best < thr; rot_k++) {
        double rot[9], x[DL_NCAND][3];
        dl_candidate_rotation(e->opt->seed + 7919u * (uint64_t)r->round +
                                  104729u * (uint64_t)rot_k,
                              i, rot);
        int nx = order_candidates(r, i, rot, step, circ, nc, x);
        for (int j = 0; j < nx && best < thr; j++) {
            rc = try_candidate(r, w, k, from, i, x[j], hints, &best, bx);
            if (rc == DL_ENOMEM || rc == DL_EINTERNAL) {
                dl_tri_rollback(s->tri);
                w->err = rc;
                return 0;
            }
        }
    }
    if (best < 0) {
        dl_tri_rollback(s->tri);
        return 0;
    }
    rc = dl_space_insert(s, i, bx, hints, NULL);
    if (!keep_move(r, w, rc, 1, &i, bx))
        return 0;
    memcpy(e->cur + 3 * (size_t)i, bx, 3 * sizeof *bx); /* i is this block's */
    w->moves++;
    return 1;
}

/* Point i at x, keeping the move: the transaction is left open. */
static int place(dl_space *s, int32_t i, const double x[3])
{
    int32_t hints[DL_MAX_COPIES];
    int rc = dl_space_remove(s, i, hints, NULL);
    return rc == DL_OK ? dl_space_insert(s, i, x, hints, NULL) : rc;
}

/* Two points at once, for the worst tets that no single move fixes: at the
 * impact bound, whatever lifts one vertex off the sliver makes another tet
 * with a neighbour as bad, which a move of a second vertex can fix. For
 * each candidate of u, v is removed once and tried at its candidates from
 * that savepoint; the pair is scored like a single move, on every tet the
 * two change together. Returns 1 when the pair was moved. */
static int improve_pair(const repair *r, worker *w, const int32_t k[3],
                        int32_t u, int32_t v, double thr)
{
    dl_space *s = &w->sp;
    const dl_engine *e = r->e;
    double best = -1, bu[3] = {0, 0, 0}, bv[3] = {0, 0, 0}, ru[9], rv[9];
    uint64_t seed = e->opt->seed + 7919u * (uint64_t)r->round + 15485863u;
    dl_candidate_rotation(seed, u, ru);
    dl_candidate_rotation(seed, v, rv);
    for (int a = 1; a < DL_NCAND && best < thr && w->err == DL_OK;
         a += PAIR_STEP) {
        double xu[3];
        int32_t hints[DL_MAX_COPIES];
        dl_engine_candidate(e, u, ru, r->cand[a], xu);
        if (!dl_engine_admissible(e, xu))
            continue;
        dl_tri_begin(s->tri);
        int rc = place(s, u, xu);
        if (rc == DL_OK)
            rc = dl_space_remove(s, v, hints, NULL);
        if (rc == DL_OK)
            rc = grow_cache(w);
        int32_t from;
        if (open_trials(r, w, k, rc, &from) != DL_OK)
            continue;
        for (int b = 1; b < DL_NCAND && best < thr; b += PAIR_STEP) {
            double xv[3], was = best;
            dl_engine_candidate(e, v, rv, r->cand[b], xv);
            if (!dl_engine_admissible(e, xv))
                continue;
            rc = try_candidate(r, w, k, from, v, xv, hints, &best, bv);
            if (rc == DL_ENOMEM || rc == DL_EINTERNAL) {
                w->err = rc;
                break;
            }
            if (best > was)
                memcpy(bu, xu, sizeof bu);
        }
        dl_tri_rollback(s->tri);
    }
    if (best < 0 || w->err != DL_OK)
        return 0;
    dl_tri_begin(s->tri);
    int rc = place(s, u, bu);
    if (rc == DL_OK)
        rc = place(s, v, bv);
    const int32_t uv[2] = {u, v};
    const double xs[6] = {bu[0], bu[1], bu[2], bv[0], bv[1], bv[2]};
    if (!keep_move(r, w, rc, 2, uv, xs))
        return 0;
    memcpy(e->cur + 3 * (size_t)u, bu, sizeof bu);
    memcpy(e->cur + 3 * (size_t)v, bv, sizeof bv);
    w->moves += 2;
    w->pairs++;
    return 1;
}

/* ---------- one round ---------- */

static int cmp_bad(const void *a, const void *b)
{
    const bad *x = a, *y = b;
    if (x->tier != y->tier)
        return x->tier - y->tier;
    if (x->colour != y->colour)
        return x->colour - y->colour;
    if (x->block != y->block)
        return (x->block > y->block) - (x->block < y->block);
    if (x->q != y->q)
        return x->q < y->q ? -1 : 1;
    int c = memcmp(x->v, y->v, sizeof x->v); /* any fixed order will do */
    return (c > 0) - (c < 0);
}

/* The block of a tet: the one holding its centroid (wrapped into the
 * periodic cell). */
static void place_bad(const repair *r, const dl_space *s, bad *b)
{
    const double *xyz = dl_tri_xyz(s->tri);
    int32_t k[3];
    for (int a = 0; a < 3; a++) {
        double c = 0;
        for (int m = 0; m < 4; m++)
            c += xyz[3 * (size_t)b->v[m] + a];
        c *= 0.25;
        if (r->g.periodic)
            c -= r->g.len[a] * floor(c / r->g.len[a]);
        k[a] = axis_block(r, a, c);
    }
    b->block = (k[0] * axis_blocks(r, 1) + k[1]) * axis_blocks(r, 2) + k[2];
    b->colour = (k[0] & 1) | (k[1] & 1) << 1 | (k[2] & 1) << 2;
}

/* The tier of a tet of quality q: how many REPAIR_STEP layers above the
 * round's floor it lies. A round at the snapped bar, far above the worst
 * tet, goes through its tets a tier at a time, every block of a tier before
 * the next, so that where the time limit cuts it the worst tets everywhere
 * have had their turn, and each tier aims at its own top (aim): the rounds
 * lift more of the tets at the faces before they stall and hand them to
 * peeling (10k jittered cube: 2.54% of the tets peeled instead of 5.13%,
 * 100k: 1.35% instead of 2.41%). Rounds at a target have one tier: there
 * the tiers lifted less (a 6000-point periodic set stalled at 22.28
 * degrees with a target of 23, which it reaches without them). */
static int tiered(const repair *r)
{
    return r->e->opt->target_dihedral <= 0 && r->thr > r->floor + REPAIR_STEP;
}

static int tier_of(const repair *r, double q)
{
    if (!tiered(r))
        return 0;
    double t = floor((q - r->floor) / REPAIR_STEP);
    return t < 0 ? 0 : t > 30 ? 30 : (int)t;
}

/* What the moves for bad tet b[j] aim at: the top of its tier. A move
 * stops at the first candidate that reaches it, so a tet far below the
 * threshold is lifted a tier's worth at the price of a band round, and
 * the tets of one round cost what the bands would; the round still counts
 * its progress against the threshold. */
static double aim(const repair *r, int32_t j)
{
    if (!tiered(r))
        return r->thr;
    double top = r->floor + REPAIR_STEP * (r->b[j].tier + 1);
    return top < r->thr ? top : r->thr;
}

/* Kept tets below the threshold (from worker 0, in step with the others),
 * by tier, colour and block, worst first; tets named by sorted vertices. */
static int collect_bad(repair *r, double thr)
{
    const worker *w = &r->w[0];
    const dl_tri *t = w->sp.tri;
    int32_t ns = dl_tri_nslots(t), n = 0, cap = 1024;
    bad *b = malloc((size_t)cap * sizeof *b);
    if (b == NULL)
        return DL_ENOMEM;
    const int32_t *tv = dl_tri_tets(t);
    for (int32_t s = 0; s < ns; s++) {
        /* 90 marks a tet the repair does not care about (infinite, outside
         * the periodic cell, or in a bounded set's skin) */
        if (tv[4 * (size_t)s] == DL_DEAD || w->q[s] >= thr || w->q[s] >= 90.0)
            continue;
        bad *nb2 = room(b, &cap, n, sizeof *b);
        if (nb2 == NULL) {
            free(b);
            return DL_ENOMEM;
        }
        b = nb2;
        b[n].q = w->q[s];
        memcpy(b[n].v, tv + 4 * (size_t)s, sizeof b[n].v);
        dl_tri_sort_tet(b[n].v);
        place_bad(r, &w->sp, &b[n]);
        b[n].tier = tier_of(r, b[n].q);
        n++;
    }
    qsort(b, (size_t)n, sizeof *b, cmp_bad);
    if (r->nbad_at != NULL) {
        memset(r->nbad_at, 0, (size_t)r->e->n * sizeof *r->nbad_at);
        for (int32_t j = 0; j < n; j++)
            for (int m = 0; m < 4; m++)
                r->nbad_at[w->sp.orig[b[j].v[m]]]++;
    }
    free(r->b);
    r->b = b;
    r->nbad = n;
    return DL_OK;
}

/* The slot of the tet with vertices v (ascending) among the n tets of
 * star, or -1. */
static int32_t find_in(const dl_tri *t, const int32_t *star, int n,
                       const int32_t v[4])
{
    const int32_t *tv = dl_tri_tets(t);
    for (int k = 0; k < n; k++) {
        int32_t u[4];
        memcpy(u, tv + 4 * (size_t)star[k], sizeof u);
        dl_tri_sort_tet(u);
        if (memcmp(u, v, sizeof u) == 0)
            return star[k];
    }
    return -1;
}

/* The slot of the tet with vertices v (ascending) in w's copy, or -1. The
 * whole star is searched even when it is huge: a partial one would depend
 * on the copy's slots. Out of memory sets w->err. */
static int32_t find_tet(worker *w, const int32_t v[4])
{
    enum { CAP = 512 };
    int32_t star[CAP];
    int n = dl_tri_star(w->sp.tri, v[0], star, CAP);
    if (n >= 0)
        return find_in(w->sp.tri, star, n, v);
    int32_t *big = n == -(1 << 30) ? NULL : malloc((size_t)-n * sizeof *big);
    int32_t s = -1;
    if (big != NULL && dl_tri_star(w->sp.tri, v[0], big, -n) == -n)
        s = find_in(w->sp.tri, big, -n, v);
    else
        w->err = DL_ENOMEM;
    free(big);
    return s;
}

static int time_is_up(const dl_engine *e)
{
    return e->opt->time_limit > 0 &&
           dl_engine_now() - e->t_start > e->opt->time_limit;
}

/* May the climb end now? Not with less than REPAIR_CLIMB_LEFT of the
 * time limit left: the rounds at the bar would be cut short, and the
 * points would go back to where the climb left them (climb_back), a
 * rebuild after the limit (the 1M jittered cube of run 18: its climb
 * stalled at 56.7 s of 60, and the clean took 66.8 s). */
#define REPAIR_CLIMB_LEFT 0.25
static int climb_may_end(const dl_engine *e)
{
    double limit = e->opt->time_limit;
    return limit <= 0 ||
           dl_engine_now() - e->t_start < (1 - REPAIR_CLIMB_LEFT) * limit;
}

static void sync_task(void *arg, int32_t kw);
static int workers_err(const repair *r);

static int defer(worker *w, int32_t j)
{
    int32_t *a = room(w->late, &w->caplate, w->nlate, sizeof *a);
    if (a == NULL)
        return DL_ENOMEM;
    w->late = a;
    w->late[w->nlate++] = j;
    return DL_OK;
}

/* Pair moves are the last resort: for bad tet b[j] in a stalled round,
 * within PAIR_BAND of the worst, and without a target only while the
 * worst is below PAIR_BELOW. */
static int pair_worthy(const repair *r, int32_t j)
{
    return r->effort >= PAIR_EFFORT && r->b[j].q < r->floor + PAIR_BAND &&
           (r->e->opt->target_dihedral > 0 || r->floor < PAIR_BELOW);
}

/* Tries the pairs of bad tet b[j]'s vertices (its periodic copies aside)
 * until a pair move kills it; returns whether it is still alive. */
static int repair_by_pairs(const repair *r, worker *w, const int32_t k[3],
                           int32_t j)
{
    const int32_t *o = w->sp.orig, *v = r->b[j].v;
    for (int a = 0; a < 4; a++)
        for (int b = a + 1; b < 4; b++) {
            int32_t pu = o[v[a]], pv = o[v[b]];
            if (w->err != DL_OK)
                return 1;
            if (pu != pv && movable(r->e, pu) && movable(r->e, pv) &&
                improve_pair(r, w, k, pu, pv, aim(r, j)) &&
                find_tet(w, v) < 0)
                return 0;
        }
    return 1;
}

/* A bad tet's own vertices v[0..4) (finite), those in most of the
 * round's bad tets first, ties in vertex order: a move stops only at a
 * candidate that lifts every tet it changes to the aim, so moving such a
 * vertex mends its other bad tets too (100k jittered periodic points at
 * target 18: 30,358 moves instead of 35,671, 6-8% less repair time; 1M at
 * target 15: 187,306 instead of 229,259, 9% less). Not when points are
 * pinned to box faces (snapped or box-shaped sets): those vertices are
 * then mostly pinned, and move within a face's plane only, and three
 * unseen 10k jittered cubes took 12-24% longer; there r->nbad_at is not
 * kept (workers_init). The counts come from the round's list, so every
 * copy agrees. */
static void most_bad_first(const repair *r, const worker *w, int32_t v[4])
{
    if (r->nbad_at == NULL)
        return;
    const int32_t *o = w->sp.orig;
    for (int a = 1; a < 4; a++)
        for (int c = a; c > 0 && r->nbad_at[o[v[c]]] >
                                     r->nbad_at[o[v[c - 1]]]; c--) {
            int32_t x = v[c];
            v[c] = v[c - 1];
            v[c - 1] = x;
        }
}

/* Bad tet b[j] on w's copy, moving points within zone k. A tet that
 * survives after its zone held a move back is deferred to the round's
 * sweep. */
static void repair_tet(repair *r, worker *w, const int32_t k[3], int32_t j)
{
    int32_t s = find_tet(w, r->b[j].v);
    double to = aim(r, j);
    if (s < 0 || w->q[s] >= to)
        return;
    /* its own vertices first (most_bad_first), then the apexes of its
     * neighbours (the vertex across the face opposite each of them: entry
     * nbr[f] of the tet array, as nbr holds 4 * slot + face): a tet that
     * none of its vertices can fix may go once the points around it have
     * moved. Vertex order, not slot order, so that every copy agrees. */
    const int32_t *tets = dl_tri_tets(w->sp.tri), *tv = tets + 4 * (size_t)s;
    const int32_t *nbr = dl_tri_nbrs(w->sp.tri) + 4 * (size_t)s;
    int32_t movers[8];
    for (int m = 0; m < 4; m++) {
        movers[m] = r->b[j].v[m];
        for (int f = 0; f < 4; f++)
            if (tv[f] == movers[m])
                movers[4 + m] = tets[nbr[f]];
    }
    most_bad_first(r, w, movers);
    int alive = 1;
    w->zone_hit = 0;
    for (int m = 0; m < 8 && alive && w->err == DL_OK; m++)
        if (movers[m] >= 0 && /* not the infinite vertex */
            improve_point(r, w, k, w->sp.orig[movers[m]], to, r->effort))
            /* a neighbour's move may help others and leave this one */
            alive = m >= 4 && find_tet(w, r->b[j].v) >= 0;
    if (alive && w->err == DL_OK && pair_worthy(r, j))
        alive = repair_by_pairs(r, w, k, j);
    if (alive && w->zone_hit && w->err == DL_OK)
        w->err = defer(w, j);
}

/* The bad tets b[lo..hi) of one block, on w's copy. */
static void repair_block(repair *r, worker *w, int32_t lo, int32_t hi)
{
    int32_t k[3];
    block_coords(r, r->b[lo].block, k);
    for (int32_t j = lo; j < hi && w->err == DL_OK && !time_is_up(r->e); j++)
        repair_tet(r, w, k, j);
}

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

/* The tets that their zones held back, on worker 0 without zones, in the
 * order of the round; then the other copies catch up. */
static int sweep(repair *r)
{
    worker *w0 = &r->w[0];
    for (int k = 1; k < r->nw; k++)
        for (int32_t j = 0; j < r->w[k].nlate; j++)
            if (defer(w0, r->w[k].late[j]) != DL_OK)
                return DL_ENOMEM;
    int32_t n = w0->nlate;
    if (n > 1)
        qsort(w0->late, (size_t)n, sizeof *w0->late, cmp_i32);
    for (int k = 0; k < r->nw; k++)
        r->w[k].nlate = 0;
    r->epoch++;
    for (int32_t j = 0; j < n && w0->err == DL_OK && !time_is_up(r->e); j++)
        repair_tet(r, w0, EVERYWHERE, w0->late[j]);
    w0->nlate = 0; /* what the sweep deferred again stays as it is */
    int rc = workers_err(r);
    if (rc == DL_OK && r->nw > 1 && w0->nlog > 0)
        rc = dl_parallel_each(r->nw, sync_task, r);
    if (rc == DL_OK)
        rc = workers_err(r);
    clear_log(w0);
    return rc;
}

static void colour_task(void *arg, int32_t kw)
{
    repair *r = arg;
    worker *w = &r->w[kw];
    for (;;) {
        int run = atomic_fetch_add(&r->next, 1);
        if (run >= r->nruns)
            return;
        repair_block(r, w, r->runs[run], r->runs[run + 1]);
    }
}

/* Did a worker other than o move, since the colour began, a vertex of
 * move m's new tets? Then they do not stand here where they stood on o's
 * copy: tet m killed may have come back with the same vertices, moved. */
static int moved_by_others(const repair *r, const worker *o, const patch *m)
{
    const int32_t *make = o->tup + 4 * (size_t)(m->tup + m->nk);
    const int32_t *orig = r->w[0].sp.orig;
    uint32_t mine = r->epoch << 3 | (uint32_t)(o - r->w);
    for (int32_t k = 0; k < 4 * m->nc; k++) {
        if (make[k] < 0)
            continue;
        uint32_t mv = r->moved[orig[make[k]]];
        if (mv >> 3 == r->epoch && mv != mine)
            return 1;
    }
    return 0;
}

/* Makes move m of worker o again on w's copy, in a transaction. */
static int remake(const repair *r, worker *w, const patch *m)
{
    int rc = DL_OK;
    dl_tri_begin(w->sp.tri);
    for (int k = 0; k < m->npts && rc == DL_OK; k++)
        rc = dl_space_move(&w->sp, m->pts[k], m->x[k], NULL);
    if (rc == DL_OK)
        rc = grow_cache(w);
    if (rc != DL_OK) {
        dl_tri_rollback(w->sp.tri);
        return rc;
    }
    cache_made(r->e, w);
    dl_tri_commit(w->sp.tri);
    return DL_OK;
}

/* Replays move m of worker o on w's copy: takes over its tets, or makes
 * it again where they do not hold here. No transaction: a failure is
 * fatal to the run. */
static int replay(const repair *r, worker *w, const worker *o,
                  const patch *m)
{
    int32_t *made = room(w->made, &w->capmade, m->nc, sizeof *made);
    if (made == NULL)
        return DL_ENOMEM;
    w->made = made;
    if (moved_by_others(r, o, m))
        return remake(r, w, m);
    const int32_t *tup = o->tup + 4 * (size_t)m->tup;
    int rc = dl_space_replay(&w->sp, m->npts, m->pts, &m->x[0][0], m->nk,
                             tup, m->nc, tup + 4 * (size_t)m->nk, made);
    if (rc == DL_EGEOM || rc == DL_EINTERNAL)
        return remake(r, w, m);
    if (rc == DL_OK)
        rc = grow_cache(w);
    for (int32_t k = 0; rc == DL_OK && k < m->nc; k++)
        w->q[made[k]] = o->tq[m->q + k];
    return rc;
}

/* Replays on worker kw's copy the moves the other workers made, in the
 * order each made them: moves of different workers touch disjoint zones. */
static void sync_task(void *arg, int32_t kw)
{
    repair *r = arg;
    worker *w = &r->w[kw];
    for (int o = 0; o < r->nw && w->err == DL_OK; o++)
        for (int32_t j = 0; o != kw && j < r->w[o].nlog; j++) {
            int rc = replay(r, w, &r->w[o], &r->w[o].log[j]);
            if (rc != DL_OK) {
                w->err = rc == DL_ENOMEM ? rc : DL_EINTERNAL;
                return;
            }
        }
}

static int workers_err(const repair *r)
{
    for (int k = 0; k < r->nw; k++)
        if (r->w[k].err != DL_OK)
            return r->w[k].err;
    return DL_OK;
}

/* One (tier, colour) group of bad tets, from b[*first] on: its blocks in
 * parallel, then every copy catches up. */
static int run_group(repair *r, int32_t *first)
{
    int32_t j = *first;
    r->nruns = 0;
    for (; j < r->nbad && r->b[j].tier == r->b[*first].tier &&
           r->b[j].colour == r->b[*first].colour; j++)
        if (j == *first || r->b[j].block != r->b[j - 1].block)
            r->runs[r->nruns++] = j;
    r->runs[r->nruns] = j;
    *first = j;
    atomic_store(&r->next, 0);
    r->epoch++;
    int rc = dl_parallel_each(r->nw, colour_task, r);
    if (rc == DL_OK && (rc = workers_err(r)) == DL_OK && r->nw > 1)
        rc = dl_parallel_each(r->nw, sync_task, r);
    if (rc == DL_OK)
        rc = workers_err(r);
    for (int k = 0; k < r->nw; k++)
        clear_log(&r->w[k]);
    return rc;
}

/* One round over the bad tets, tier by tier, each colour by colour, with
 * the sweep after each tier; *moves receives the number of moves made. */
static int run_round(repair *r, double thr, int effort, int32_t *moves)
{
    r->thr = thr;
    r->effort = effort;
    r->shift = (r->round & 1) ? 0.5 : 0.0;
    int rc = collect_bad(r, thr);
    free(r->runs);
    r->runs = malloc(((size_t)r->nbad + 1) * sizeof *r->runs);
    if (rc != DL_OK || r->runs == NULL)
        return DL_ENOMEM;
    for (int k = 0; k < r->nw; k++)
        r->w[k].moves = r->w[k].pairs = 0;
    for (int32_t j = 0; j < r->nbad && rc == DL_OK && !time_is_up(r->e);) {
        int tier = r->b[j].tier;
        rc = run_group(r, &j);
        if (rc == DL_OK && (j == r->nbad || r->b[j].tier != tier ||
                            time_is_up(r->e)))
            rc = sweep(r);
    }
    *moves = 0;
    for (int k = 0; k < r->nw; k++) {
        *moves += r->w[k].moves;
        r->e->repair_pairs += r->w[k].pairs;
    }
    r->e->repair_moves += *moves;
    return rc;
}

/* One half of the slots for shortfall: its sum and its worst tet. */
typedef struct short_job {
    const repair *r;
    double thr;
    int64_t d[2];
    double m[2];
} short_job;

static void short_task(void *arg, int32_t k)
{
    short_job *j = arg;
    const worker *w = &j->r->w[0];
    const int32_t *tv = dl_tri_tets(w->sp.tri);
    int32_t lo, hi;
    dl_half(dl_tri_nslots(w->sp.tri), k, &lo, &hi);
    int64_t d = 0;
    double m = 90;
    for (int32_t s = lo; s < hi; s++)
        if (tv[4 * (size_t)s] != DL_DEAD) {
            double q = w->q[s];
            m = q < m ? q : m;
            d += q < j->thr ? (int64_t)((j->thr - q) * 0x1p24) : 0;
        }
    j->d[k] = d;
    j->m[k] = m;
}

/* How far the tets below thr fall short of it, in all; with worst != NULL
 * also the worst tet (one pass over the slots for both, in two halves: a
 * 1M repair scanned its 8M slots a dozen times, 0.35 s on one thread).
 * The sum is taken in fixed point (2^-24 degree), so that it does not
 * depend on the order of the slots, which differs with the thread count. */
static double shortfall(const repair *r, double thr, double *worst)
{
    short_job j = {r, thr, {0, 0}, {90, 90}};
    dl_parallel_halves(r->e->threads, short_task, &j);
    if (worst != NULL)
        *worst = fmin(j.m[0], j.m[1]);
    return (double)(j.d[0] + j.d[1]) * 0x1p-24;
}

/* ---------- the driver ---------- */

/* Every slot's quality, for worker k's cache, in chunks of the slots in
 * parallel. */
typedef struct cache_job {
    repair *r;
    int k;
} cache_job;

static void quality_task(void *arg, int32_t c)
{
    const cache_job *job = arg;
    worker *w = &job->r->w[job->k];
    int32_t hi = dl_chunk_end(dl_tri_nslots(w->sp.tri), c);
    for (int32_t t = c * DL_CHUNK; t < hi; t++)
        w->q[t] = slot_quality(job->r->e, &w->sp, t);
}

static int cache_quality(repair *r, int k)
{
    cache_job job = {r, k};
    return dl_parallel_for(r->e->threads,
                           dl_chunks(dl_tri_nslots(r->w[k].sp.tri)),
                           quality_task, &job);
}

/* Worker 0 works on the engine's space, the others on copies of it. */
static int workers_init(repair *r)
{
    dl_engine *e = r->e;
    int nw = e->threads < REPAIR_COPIES ? e->threads : REPAIR_COPIES;
    r->w = calloc((size_t)(nw > 0 ? nw : 1), sizeof *r->w);
    r->moved = calloc((size_t)e->n + 1, sizeof *r->moved);
    /* pinned points: most_bad_first is off, and needs no counts */
    r->nbad_at = e->fix != NULL ? NULL
                                : calloc((size_t)e->n + 1, sizeof *r->nbad_at);
    if (r->w == NULL || r->moved == NULL ||
        (e->fix == NULL && r->nbad_at == NULL))
        return DL_ENOMEM;
    r->nw = 1;
    r->w[0].sp = e->sp;
    int rc = grow_cache(&r->w[0]);
    if (rc == DL_OK)
        rc = mark_skin(e, e->opt->target_dihedral > 0
                              ? e->opt->target_dihedral
                              : DL_SLIVER_DIHEDRAL);
    if (rc == DL_OK)
        rc = cache_quality(r, 0);
    for (; rc == DL_OK && r->nw < nw; r->nw++) {
        worker *w = &r->w[r->nw];
        if (dl_space_copy(&e->sp, &w->sp, NULL) != DL_OK ||
            (w->q = dl_big_realloc(NULL, (size_t)r->w[0].qcap *
                                        sizeof *w->q)) == NULL) {
            dl_space_free_copy(&w->sp);
            rc = DL_ENOMEM;
            break;
        }
        w->qcap = r->w[0].qcap;
        dl_parallel_copy(e->threads, w->q, r->w[0].q,
                         (size_t)w->qcap * sizeof *w->q);
    }
    return rc;
}

static void workers_free(repair *r)
{
    for (int k = 0; r->w != NULL && k < r->nw; k++) {
        if (k > 0)
            dl_space_free_copy(&r->w[k].sp);
        free(r->w[k].q);
        free(r->w[k].log);
        free(r->w[k].tup);
        free(r->w[k].tq);
        free(r->w[k].made);
        free(r->w[k].late);
        free(r->w[k].hole);
    }
    free(r->w);
    free(r->moved);
    free(r->nbad_at);
    free(r->b);
    free(r->runs);
}

/* ---------- tets given up to peeling ---------- */

/* With snapped box faces the repair stalls on tets at the boundary that no
 * move within the balls can mend (across the edges of the box, where points
 * slide only along a line, or over points just under a face). Left among
 * the bad tets they would hold the worst down, and the repair would spend
 * its time limit on them with the tets inside still below the bar (a 100k
 * jittered cube: 5000 tets under the faces took 45 s of stalled rounds).
 * So at the first stall below the bar, every tet that peeling would take
 * if the repair stopped there is handed to it: the same peel is run on the
 * repair's copy. A handed tet is frozen (LOST_Q): no move may destroy it,
 * so that peeling finds at the end what it was handed; a move that could
 * mend it would also cut the path through bad tets by which peeling
 * reaches those behind it (an unseen tet of 16.95 degrees stayed so). If
 * peeling would take nothing, the stuck tets near the worst are given up
 * anyway (cached as 90, which a move may destroy), so that the rest goes
 * on. */

/* Caches quality q for tet s (slot s of worker 0) in every copy. */
static void lose(repair *r, int32_t s, double q)
{
    int32_t v[4];
    memcpy(v, dl_tri_tets(r->w[0].sp.tri) + 4 * (size_t)s, sizeof v);
    dl_tri_sort_tet(v);
    r->w[0].q[s] = q;
    for (int k = 1; k < r->nw; k++) {
        int32_t m = find_tet(&r->w[k], v);
        if (m >= 0)
            r->w[k].q[m] = q;
    }
    r->nlost++;
}

/* Hands to peeling the tets it would remove if the repair stopped now
 * (dl_peel at bar thr on worker 0's copy, with the final peel's rules, so
 * that what is handed here is what peeling takes at the end), unless that
 * is more than share of the tets; or with anywhere gives up every tet
 * below thr. Neither depends on slot order. Returns how many (-1: out of
 * memory). */
static int32_t give_up(repair *r, double thr, int anywhere, double share)
{
    const worker *w = &r->w[0];
    const dl_engine *e = r->e;
    int32_t ns = dl_tri_nslots(w->sp.tri), old = r->nlost, peeled = 0;
    uint8_t *skip = anywhere ? NULL : calloc((size_t)ns + 1, 1);
    int rc = anywhere || skip != NULL ? DL_OK : DL_ENOMEM;
    dl_peel_rules rules = {thr, thr, e->home != NULL, e->skin};
    if (rc == DL_OK && !anywhere)
        rc = dl_peel(&w->sp, &rules, e->threads, skip, &peeled);
    int32_t kept = 0;
    for (int32_t s = 0; rc == DL_OK && !anywhere && s < ns; s++)
        kept += dl_space_kept(&w->sp, s);
    int take = anywhere || peeled <= share * kept; /* else too dear yet */
    for (int32_t s = 0; rc == DL_OK && take && s < ns; s++)
        if (anywhere && dl_space_kept(&w->sp, s) && w->q[s] < thr)
            lose(r, s, 90.0);
        else if (!anywhere && skip[s] && w->q[s] < LOST_Q)
            lose(r, s, LOST_Q);
    free(skip);
    for (int k = 1; k < r->nw; k++)
        if (r->w[k].err != DL_OK)
            rc = r->w[k].err;
    return rc != DL_OK ? -1 : r->nlost - old;
}

/* Snapped faces, peeling and no target: the repair that climbs in bands
 * first (end_climb), then works at the sliver bar and hands to peeling
 * what stalls there. */
static int climbs(const dl_engine *e)
{
    return e->home != NULL && e->opt->peel && e->opt->target_dihedral <= 0;
}

/* The top of a round's band without a target. The repair lifts the worst
 * tets a band at a time, REPAIR_STEP above the worst. With snapped faces,
 * once the climb is over (see end_climb), it aims at the sliver bar while
 * the worst is below it, as a target would, and at the bar alone: the
 * boundary is then handed to peeling at the stalls, and the few tets left
 * below the bar get rounds of their own, with more candidates each,
 * instead of rounds over every tet in a band 3 degrees wide (an unseen
 * 100k jittered cube: 17.36 degrees on the time limit with bands, 18.0004
 * without). */
static double band_top(const dl_engine *e, double worst)
{
    return !e->skin_hull && climbs(e) && worst < DL_SLIVER_DIHEDRAL
               ? DL_SLIVER_DIHEDRAL
               : worst + REPAIR_STEP;
}

/* With snapped faces and no target the repair first climbs as it would
 * without them: in bands, with every hull face growing skin. Rounds at the
 * bar over every tet below it from the start cost too much for the time
 * limit at 1M points (one round did not end in 60 s, and the blocks it had
 * not reached kept their slivers), and bands stall, round after round, on
 * tets at the faces that no move mends. When the bands reach the bar, or
 * stall for REPAIR_PATIENCE rounds, the climb ends: the skin shrinks to
 * what grows from the box's edges, and the tets on the faces are the
 * repair's again, for the rounds at the bar and the hand-over to peeling
 * at their stalls (handing them over at once, when peeling would take
 * under 2% of the tets, peeled 1.10% of a 100k Poisson-disk cube instead
 * of 0.17%). If the time limit ends the climb, peeling takes the skin, as
 * without snapping. worst is the worst tet now, which the caller has just
 * scanned for. Returns an error code. */
static int end_climb(repair *r, double worst)
{
    dl_engine *e = r->e;
    r->climb_worst = worst;
    if (r->climb_pos == NULL &&
        (r->climb_pos = malloc((size_t)e->n * 3 * sizeof *e->cur)) == NULL)
        return DL_ENOMEM;
    memcpy(r->climb_pos, e->cur, (size_t)e->n * 3 * sizeof *e->cur);
    e->skin_hull = 0;
    free(r->climb_skin);
    r->climb_skin = e->skin;
    e->skin = NULL;
    int rc = mark_skin(e, DL_SLIVER_DIHEDRAL);
    for (int k = 0; rc == DL_OK && k < r->nw; k++)
        rc = cache_quality(r, k);
    return rc;
}

/* After stalled rounds without progress below the bar (the target, or
 * without one the sliver bar), hands to peeling the tets it would take, or
 * after REPAIR_LOSE_ANY gives up those within PAIR_BAND of the worst. 1 if
 * some were. */
static int lose_stuck(repair *r, double worst, int stalled, int *rc)
{
    const dl_engine *e = r->e;
    double target = e->opt->target_dihedral;
    double bar = target > 0 ? target : DL_SLIVER_DIHEDRAL;
    if (e->home == NULL || !e->opt->peel || worst >= bar)
        return 0; /* without snapped faces the skin is given up at start */
    /* at the first stall only if peeling would take few: then the rounds
     * after it would spend their time on tets peeling takes anyway, while
     * where it would take many (the outer layer is a larger share of a
     * smaller set) another round still saves some of them */
    double share = stalled >= REPAIR_LOSE_LAST   ? 1.0
                   : stalled >= REPAIR_LOSE_LATE ? REPAIR_LATE_SHARE
                                                 : REPAIR_HAND_SHARE;
    int32_t gone = give_up(r, bar, 0, share);
    if (gone == 0 && stalled >= REPAIR_LOSE_ANY) /* out of peeling's reach */
        gone = give_up(r, worst + PAIR_BAND, 1, 1.0);
    if (gone < 0)
        *rc = DL_ENOMEM;
    return gone > 0;
}

/* Half k of the slots for worst_outside_skin. */
typedef struct worst_job {
    const dl_engine *e;
    double m[2];
} worst_job;

static void worst_task(void *arg, int32_t k)
{
    worst_job *j = arg;
    const dl_engine *e = j->e;
    int32_t lo, hi;
    dl_half(dl_tri_nslots(e->sp.tri), k, &lo, &hi);
    double m = 90;
    for (int32_t s = lo; s < hi; s++)
        if (dl_space_kept(&e->sp, s) &&
            !(e->skin != NULL && in_skin(e, &e->sp, s)))
            m = fmin(m, dl_space_min_dihedral(&e->sp, s));
    j->m[k] = m;
}

/* The worst kept tet outside the skin, from the positions. */
static double worst_outside_skin(const dl_engine *e)
{
    worst_job j = {e, {90, 90}};
    dl_parallel_halves(e->threads, worst_task, &j);
    return fmin(j.m[0], j.m[1]);
}

/* The time limit fell after the climb, in the rounds at the bar. Those
 * rounds take back the tets at the faces that the climb left to peeling,
 * and to mend one a move may make a tet inside almost as bad, which
 * peeling cannot reach; stopped midway they leave both. So the climb's
 * skin goes back to peeling, as if the limit had ended the climb, and
 * when the worst tet outside it is worse than when the climb ended, the
 * points go back to where they were then (a rebuild): more time must not
 * give a worse mesh. Before this, a 10k jittered cube came out at 12.97
 * degrees with a limit of 0.4 s (in the climb) but at 6.93 with 1 s and
 * 9.60 with 4 s, and a 1M cube whose climb ended 3 s before the default
 * limit at 3.54 degrees, with 244 tets peeled. Runs after workers_free.
 * Sets e->repair_worst. [fails: oom|geom|range] */
static int climb_back(repair *r)
{
    dl_engine *e = r->e;
    e->skin_hull = 1;
    free(e->skin);
    e->skin = r->climb_skin;
    r->climb_skin = NULL;
    e->repair_worst = worst_outside_skin(e);
    if (e->repair_worst >= r->climb_worst)
        return DL_OK;
    /* the same points give the same tets, and so climb_worst again */
    memcpy(e->cur, r->climb_pos, (size_t)e->n * 3 * sizeof *e->cur);
    e->repair_worst = r->climb_worst;
    return dl_space_rebuild(&e->sp, e->cur, e->opt->seed, e->err);
}

/* Stalled rounds before the repair stops, with the worst tet at worst. */
static int patience(const dl_engine *e, double worst)
{
    if (worst < DL_SLIVER_DIHEDRAL)
        return REPAIR_PATIENCE_SLIVER;
    return e->home != NULL && e->opt->target_dihedral <= 0
               ? REPAIR_PATIENCE_FACES
               : REPAIR_PATIENCE;
}

/* Rounds over the tets below a threshold: the target, or without one a
 * level a little above the worst tet. A round makes progress when the worst
 * tet rises or the tets below the level fall short of it by less in all:
 * the worst alone is too coarse a measure, as the last stubborn tets often
 * give way only after their neighbours have moved. Each round without
 * progress tries more candidates per point (effort). */
int dl_repair_run(dl_engine *e)
{
    repair r;
    memset(&r, 0, sizeof r);
    r.e = e;
    atomic_init(&r.next, 0);
    dl_candidates(r.cand);
    grid_init(&r);
    double target = e->opt->target_dihedral, thr = target;
    /* the climb (end_climb) lasts while every hull face grows skin */
    e->skin_hull = climbs(e);
    int rc = workers_init(&r);
    double stop_at = target > 0 ? target : DL_REPAIR_CEILING;
    const char *reached = target > 0 ? "target" : "ceiling";
    int stalled = 0; /* rounds in a row without progress */
    double gmin = 90; /* the worst tet, before each round */
    if (rc == DL_OK)
        shortfall(&r, 0, &gmin);
    for (r.round = 0; rc == DL_OK && r.round < REPAIR_ROUNDS; r.round++) {
        e->repair_stop = "converged";
        if (gmin >= stop_at) {
            e->repair_stop = reached;
            break;
        }
        if (e->skin_hull && gmin + REPAIR_STEP >= DL_SLIVER_DIHEDRAL &&
            climb_may_end(e)) {
            if ((rc = end_climb(&r, gmin)) != DL_OK)
                break;
            shortfall(&r, 0, &gmin);
        }
        if (target <= 0)
            thr = band_top(e, gmin);
        r.floor = gmin;
        double before = shortfall(&r, thr, NULL), after;
        int32_t moves = 0;
        rc = run_round(&r, thr, 2 * stalled, &moves);
        e->repair_rounds++;
        if (rc != DL_OK)
            break;
        double left = shortfall(&r, thr, &after);
        if (e->opt->progress &&
            e->opt->progress(e->opt->progress_ctx, "repair",
                             target > 0 ? fmin(1.0, after / target) : 0.5))
            rc = DL_ECANCEL;
        else if (time_is_up(e)) {
            e->repair_stop = "time_limit";
            break;
        }
        if (after >= stop_at) {
            e->repair_stop = reached;
            break;
        }
        int progress = moves > 0 && (after >= gmin + REPAIR_GAIN ||
                       left <= (1 - REPAIR_SHRINK) * before);
        stalled = progress ? 0 : stalled + 1;
        gmin = after;
        if (e->skin_hull) {
            if (stalled >= REPAIR_PATIENCE && climb_may_end(e)) {
                if ((rc = end_climb(&r, gmin)) != DL_OK)
                    break;
                stalled = 0;
                shortfall(&r, 0, &gmin);
            }
            continue;
        }
        /* each round rotates the candidates and tries more: give it a few */
        if (stalled >= REPAIR_LOSE && lose_stuck(&r, after, stalled, &rc)) {
            stalled = 0;
            shortfall(&r, 0, &gmin);
            continue;
        }
        if (rc != DL_OK || stalled >= patience(e, after))
            break;
    }
    if (r.round == REPAIR_ROUNDS)
        e->repair_stop = "round_limit";
    if (rc == DL_OK)
        shortfall(&r, 0, &e->repair_worst);
    int cut = rc == DL_OK && climbs(e) && !e->skin_hull &&
              strcmp(e->repair_stop, "time_limit") == 0 &&
              e->repair_worst < DL_SLIVER_DIHEDRAL;
    workers_free(&r);
    if (cut)
        rc = climb_back(&r);
    free(r.climb_pos);
    free(r.climb_skin);
    return rc;
}
