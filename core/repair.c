/* repair.c: after the pass, re-move vertices of the worst tets.
 * A candidate move of p is scored by the exact Delaunay change it causes: it
 * is applied inside a transaction (remove p, re-insert at p', for p and its
 * periodic copies), and the worst min dihedral over every tet it created is
 * compared with the worst over every tet it destroyed, including the ones
 * that filled the hole p left and those p' then conflicted with. Only moves
 * that raise that local minimum are kept, so the global minimum never goes
 * down. Candidates lie in the ball of radius phi N(p) around p's ORIGINAL
 * position, so repeated moves never drift past the impact bound. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine_internal.h"

#define REPAIR_CAND 24   /* candidates tried per vertex per attempt */
#define REPAIR_ROUNDS 1000
#define REPAIR_STEP 3.0  /* degrees above the worst tet, without target */
#define REPAIR_PATIENCE 5 /* rounds without progress before giving up */
#define REPAIR_GAIN 0.1  /* progress: the worst rises this many degrees */
#define REPAIR_SHRINK 0.2 /* or the shortfall below thr falls by this */

typedef struct repair {
    dl_engine *e;
    double *q;       /* per tet slot: min dihedral of kept tets, else 90 */
    int32_t qcap;
    double cand[DL_NCAND][3];
    int32_t round;
} repair;

typedef struct bad {
    double q;
    int32_t slot;
    int32_t v[4];
} bad;

/* Bounded sets have a skin: between the convex hull and the outer layer of
 * points lie flat tets whose vertices are nearly coplanar points of that
 * layer. Moves of phi N(p) cannot unflatten a whole layer, so the repair
 * leaves the skin to peeling instead of spending its time limit there. The
 * skin is found once, when the repair starts: the bad tets reachable from
 * the hull through bad tets; a tet counts as skin when it has a hull face or
 * all four of its vertices are skin vertices. */

/* Has tet t a hull face that can grow skin? On a box face whose points
 * are pinned to it (e->fix) no skin grows: those tets are the repair's. */
static int hull_face(const dl_engine *e, int32_t t)
{
    const int32_t *tv = dl_tri_tets(e->sp.tri), *nb = dl_tri_nbrs(e->sp.tri);
    for (int i = 0; i < 4; i++) {
        const int32_t *m = tv + (nb[4 * (size_t)t + i] & ~3);
        if (m[0] != DL_VINF && m[1] != DL_VINF && m[2] != DL_VINF &&
            m[3] != DL_VINF)
            continue;
        if (e->fix == NULL)
            return 1;
        for (int j = 0; j < 4; j++)
            if (j != i && e->fix[tv[4 * (size_t)t + j]] == 0)
                return 1;
    }
    return 0;
}

static int in_skin(const repair *r, int32_t t)
{
    const dl_tri *tri = r->e->sp.tri;
    if (hull_face(r->e, t))
        return 1;
    const int32_t *v = dl_tri_tets(tri) + 4 * (size_t)t;
    return r->e->skin[v[0]] && r->e->skin[v[1]] && r->e->skin[v[2]] &&
           r->e->skin[v[3]];
}


static double slot_quality(const repair *r, int32_t t)
{
    const dl_space *s = &r->e->sp;
    if (!dl_space_kept(s, t) || (r->e->skin != NULL && in_skin(r, t)))
        return 90.0;
    return dl_space_min_dihedral(s, t);
}

static int mark_skin(repair *r, double thr)
{
    const dl_tri *t = r->e->sp.tri;
    if (r->e->sp.periodic)
        return DL_OK;
    int32_t ns = dl_tri_nslots(t);
    r->e->skin = calloc((size_t)dl_tri_npoints(t) + 1, 1);
    uint8_t *seen = calloc((size_t)ns + 1, 1);
    int32_t *stack = malloc(((size_t)ns + 1) * sizeof *stack);
    if (r->e->skin == NULL || seen == NULL || stack == NULL) {
        free(seen);
        free(stack);
        return DL_ENOMEM;
    }
    const int32_t *tv = dl_tri_tets(t), *nb = dl_tri_nbrs(t);
    int32_t top = 0;
    for (int32_t s = 0; s < ns; s++)
        if (dl_space_kept(&r->e->sp, s) && hull_face(r->e, s)) {
            seen[s] = 1;
            stack[top++] = s;
        }
    while (top > 0) {
        int32_t s = stack[--top];
        if (!hull_face(r->e, s) &&
            dl_space_min_dihedral(&r->e->sp, s) >= thr)
            continue;
        for (int i = 0; i < 4; i++) {
            int32_t v = tv[4 * (size_t)s + i], m = nb[4 * (size_t)s + i] >> 2;
            r->e->skin[v] = 1;
            if (!seen[m] && dl_space_kept(&r->e->sp, m)) {
                seen[m] = 1;
                stack[top++] = m;
            }
        }
    }
    free(seen);
    free(stack);
    return DL_OK;
}

static int grow_cache(repair *r)
{
    int32_t ns = dl_tri_nslots(r->e->sp.tri);
    if (ns <= r->qcap)
        return DL_OK;
    int32_t cap = ns + ns / 2 + 16;
    double *q = realloc(r->q, (size_t)cap * sizeof *q);
    if (q == NULL)
        return DL_ENOMEM;
    r->q = q;
    r->qcap = cap;
    return DL_OK;
}

/* Worst quality among the tets the open transaction destroyed (only those
 * that existed before it: their cached quality is valid) and among those it
 * created and kept alive. The second stops at the first created tet no
 * better than bar or than the first (the candidate has lost by then), so
 * most losing candidates cost a few quality evaluations, not all. */
static void tx_score(const repair *r, double bar, double *old_min,
                     double *new_min)
{
    const dl_space *s = &r->e->sp;
    const dl_tri *t = s->tri;
    const int32_t *tv = dl_tri_tets(t);
    double lo = 90, hi = 90;
    for (int32_t k = 0; k < dl_tri_nkilled(t); k++)
        if (dl_tri_killed_tet(t, k) != NULL) {
            double q = r->q[dl_tri_killed_slot(t, k)];
            if (q < lo)
                lo = q;
        }
    bar = fmax(bar, lo + 1e-9);
    const int32_t *c = dl_tri_created(t);
    for (int32_t k = 0; k < dl_tri_ncreated(t) && hi > bar; k++)
        if (tv[4 * (size_t)c[k]] != DL_DEAD) {
            double q = slot_quality(r, c[k]);
            if (q < hi)
                hi = q;
        }
    *old_min = lo;
    *new_min = hi;
}

static void commit(repair *r, int32_t i, const double x[3])
{
    dl_tri *t = r->e->sp.tri;
    const int32_t *c = dl_tri_created(t), *tv = dl_tri_tets(t);
    for (int32_t k = 0; k < dl_tri_ncreated(t); k++)
        if (tv[4 * (size_t)c[k]] != DL_DEAD)
            r->q[c[k]] = slot_quality(r, c[k]);
    dl_tri_commit(t);
    memcpy(r->e->cur + 3 * (size_t)i, x, 3 * sizeof *x);
    r->e->repair_moves++;
}

/* Scores candidate x for point i from the savepoint after its removal;
 * keeps it in *best/bx when it improves on what it destroys and on the best
 * so far. Returns an error code (DL_EGEOM for a refused position). */
static int try_candidate(repair *r, int32_t i, const double x[3],
                         int32_t *hints, double *best, double bx[3])
{
    dl_space *s = &r->e->sp;
    double lo, hi;
    int rc = dl_space_insert(s, i, x, hints, NULL);
    if (rc == DL_OK && (rc = grow_cache(r)) == DL_OK) {
        tx_score(r, *best, &lo, &hi);
        if (hi > lo + 1e-9 && hi > *best) {
            *best = hi;
            memcpy(bx, x, 3 * sizeof *x);
        }
    }
    dl_tri_rollback_to_mark(s->tri);
    return rc;
}

/* Tries the candidates of point i: removes it (and its copies) once, then
 * inserts it at each candidate from that savepoint. Keeps the best if it
 * improves on what it destroys, stopping early at one that reaches thr.
 * effort 0 tries every other candidate under one rotation; effort k > 0
 * all of them under k rotations, for the tets that resisted.
 * Returns 1 when a move was made. */
static int improve_point(repair *r, int32_t i, double thr, int effort,
                         int *err)
{
    dl_space *s = &r->e->sp;
    int32_t hints[DL_MAX_COPIES];
    double best = -1, bx[3] = {0, 0, 0};
    if (r->e->fix != NULL && r->e->fix[i] == 7)
        return 0; /* a corner of a box: every candidate is the point */
    dl_tri_begin(s->tri);
    int rc = dl_space_remove(s, i, hints, NULL);
    if (rc != DL_OK) {
        dl_tri_rollback(s->tri);
        if (rc == DL_ENOMEM || rc == DL_EINTERNAL)
            *err = rc;
        return 0;
    }
    dl_tri_mark(s->tri);
    int nrot = effort > 0 ? effort : 1;
    int step = effort > 0 ? 1 : DL_NCAND / REPAIR_CAND;
    for (int k = 0; k < nrot && best < thr; k++) {
        double rot[9];
        dl_candidate_rotation(r->e->opt->seed + 7919u * (uint64_t)r->round +
                                  104729u * (uint64_t)k,
                              i, rot);
        for (int j = 1; j < DL_NCAND && best < thr; j += step) {
            double x[3];
            dl_engine_candidate(r->e, i, rot, r->cand[j], x);
            if (!dl_engine_admissible(r->e, x))
                continue;
            rc = try_candidate(r, i, x, hints, &best, bx);
            if (rc == DL_ENOMEM || rc == DL_EINTERNAL) {
                dl_tri_rollback(s->tri);
                *err = rc;
                return 0;
            }
        }
    }
    if (best < 0) {
        dl_tri_rollback(s->tri);
        return 0;
    }
    rc = dl_space_insert(s, i, bx, hints, NULL);
    if (rc == DL_OK)
        rc = grow_cache(r);
    if (rc != DL_OK) {
        dl_tri_rollback(s->tri);
        *err = rc == DL_EGEOM ? DL_EINTERNAL : rc;
        return 0;
    }
    commit(r, i, bx);
    return 1;
}

static int cmp_bad(const void *a, const void *b)
{
    const bad *x = a, *y = b;
    if (x->q != y->q)
        return x->q < y->q ? -1 : 1;
    return (x->slot > y->slot) - (x->slot < y->slot);
}

/* Kept tets below the threshold, worst first. */
static int collect_bad(const repair *r, double thr, bad **out, int32_t *nb)
{
    const dl_tri *t = r->e->sp.tri;
    int32_t ns = dl_tri_nslots(t), n = 0, cap = 1024;
    bad *b = malloc((size_t)cap * sizeof *b);
    if (b == NULL)
        return DL_ENOMEM;
    const int32_t *tv = dl_tri_tets(t);
    for (int32_t s = 0; s < ns; s++) {
        /* 90 marks a tet the repair does not care about (infinite, outside
         * the periodic cell, or in a bounded set's skin) */
        if (tv[4 * (size_t)s] == DL_DEAD || r->q[s] >= thr ||
            r->q[s] >= 90.0)
            continue;
        if (n == cap) {
            cap *= 2;
            bad *nb2 = realloc(b, (size_t)cap * sizeof *b);
            if (nb2 == NULL) {
                free(b);
                return DL_ENOMEM;
            }
            b = nb2;
        }
        b[n].q = r->q[s];
        b[n].slot = s;
        memcpy(b[n].v, tv + 4 * (size_t)s, sizeof b[n].v);
        n++;
    }
    qsort(b, (size_t)n, sizeof *b, cmp_bad);
    *out = b;
    *nb = n;
    return DL_OK;
}

static int still_there(const repair *r, const bad *b)
{
    const int32_t *v = dl_tri_tets(r->e->sp.tri) + 4 * (size_t)b->slot;
    return memcmp(v, b->v, sizeof b->v) == 0;
}

static int time_is_up(const dl_engine *e)
{
    return e->opt->time_limit > 0 &&
           dl_engine_now() - e->t_start > e->opt->time_limit;
}

/* One round over the bad tets; returns the number of moves made. */
static int run_round(repair *r, double thr, int effort, int32_t *moves)
{
    bad *b;
    int32_t nb;
    int rc = collect_bad(r, thr, &b, &nb), err = DL_OK;
    if (rc != DL_OK)
        return rc;
    *moves = 0;
    const dl_engine *e = r->e;
    for (int32_t k = 0; k < nb && err == DL_OK; k++) {
        if (!still_there(r, &b[k]) || r->q[b[k].slot] >= thr)
            continue;
        /* its own vertices first, then the apexes of its neighbours (the
         * vertex across face j: entry nbr[j] of the tet array, as nbr
         * holds 4 * slot + face): a tet that none of its vertices can fix
         * may go once the points around it have moved */
        int32_t movers[8];
        const int32_t *nbr = dl_tri_nbrs(e->sp.tri) + 4 * (size_t)b[k].slot;
        for (int j = 0; j < 4; j++) {
            movers[j] = b[k].v[j];
            movers[4 + j] = dl_tri_tets(e->sp.tri)[nbr[j]];
        }
        int moved = 0;
        for (int j = 0; j < 8 && !moved && err == DL_OK; j++)
            if (movers[j] >= 0) /* not the infinite vertex */
                moved = improve_point(r, e->sp.orig[movers[j]], thr, effort,
                                      &err);
        *moves += moved;
        if (time_is_up(e))
            break;
    }
    free(b);
    return err;
}

/* How far the tets below thr fall short of it, in all; with worst != NULL
 * also the worst tet (one pass over the slots for both). */
static double shortfall(const repair *r, double thr, double *worst)
{
    const dl_tri *t = r->e->sp.tri;
    const int32_t *tv = dl_tri_tets(t);
    double d = 0, m = 90;
    for (int32_t s = 0; s < dl_tri_nslots(t); s++)
        if (tv[4 * (size_t)s] != DL_DEAD) {
            double q = r->q[s];
            m = q < m ? q : m;
            d += q < thr ? thr - q : 0;
        }
    if (worst != NULL)
        *worst = m;
    return d;
}

/* Rounds over the tets below a threshold: the target, or without one a
 * level a little above the worst tet. A round makes progress when the worst
 * tet rises or the tets below the level fall short of it by less in all:
 * the worst alone is too coarse a measure, as the last stubborn tets often
 * give way only after their neighbours have moved. Each round without
 * progress tries more candidates per point (effort). */
int dl_repair_run(dl_engine *e)
{
    repair r = {e, NULL, 0, {{0}}, 0};
    dl_candidates(r.cand);
    int rc = grow_cache(&r);
    if (rc == DL_OK)
        rc = mark_skin(&r, e->opt->target_dihedral > 0
                                   ? e->opt->target_dihedral
                                   : DL_SKIN_DIHEDRAL);
    for (int32_t s = 0; rc == DL_OK && s < dl_tri_nslots(e->sp.tri); s++)
        r.q[s] = slot_quality(&r, s);
    double target = e->opt->target_dihedral, thr = target;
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
        if (target <= 0)
            thr = gmin + REPAIR_STEP;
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
        if (stalled == REPAIR_PATIENCE)
            break; /* each round rotates the candidates: give it a few */
    }
    if (r.round == REPAIR_ROUNDS)
        e->repair_stop = "round_limit";
    free(r.q);
    return rc;
}
