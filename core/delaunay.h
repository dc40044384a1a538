/* delaunay.h: a dynamic 3D Delaunay triangulation (dl_tri) with adjacency,
 * supporting bulk build, insert (Bowyer-Watson), remove, move, and
 * transactions that can be rolled back (the repair loop tries a move, scores
 * it, and keeps or undoes it).
 *
 * Layout (after MMG): points xyz[3v], tets tet[4t], neighbours nbr[4t+i] =
 * 4t'+i' (the tet across face i and the index of the same face in t').
 * Face i is opposite vertex i; its vertices are DL_FACE[i][0..2], ordered so
 * that its normal points out of the tet. Every finite tet is positively
 * oriented (dl_orient3d > 0). The convex hull is closed by tets with the
 * infinite vertex DL_VINF; replacing DL_VINF by a point far beyond the hull
 * face makes such a tet positive too. Dead tets have tet[4t] == DL_DEAD.
 * Ties (cospherical points) are broken by dl_insphere_sos, so the
 * triangulation of a point set is unique whatever the insertion order.
 * Not thread-safe for writing; concurrent readers of a quiescent dl_tri are
 * fine. */
#ifndef DL_DELAUNAY_H
#define DL_DELAUNAY_H

#include <stdint.h>

#include "err.h"

#define DL_VINF (-2)
#define DL_DEAD (-1)

extern const int DL_FACE[4][3];

typedef struct dl_tri dl_tri;

/* A new empty triangulation. [fails: oom] */
dl_tri *dl_tri_new(dl_err *err);
void dl_tri_free(dl_tri *t);

/* Empties t and triangulates np points xyz[3*np] (copied; vertex v is
 * xyz[3v..]). Inserts in BRIO order (random rounds, each in Hilbert order,
 * the randomness seeded by seed). The points must be distinct and not all
 * coplanar. From 65536 points on, the last rounds insert on both sides of
 * a median plane at once, on two threads if threads >= 2. Then the tets
 * are renumbered by their least vertex, so that the tets of points close
 * in index lie close in memory. The result is the same, slot for slot,
 * whatever threads is. [fails: oom|geom|range] */
int dl_tri_build(dl_tri *t, const double *xyz, int32_t np, uint64_t seed,
                 int threads, dl_err *err);

/* Frees the spare arrays that a build sorts its tets into (see
 * dl_tri_build) and keeps for the next build. [fails: none] */
void dl_tri_drop_spare(dl_tri *t);

/* Accessors. Pointers are borrowed and valid until the next modification. */
int32_t dl_tri_npoints(const dl_tri *t);
int32_t dl_tri_nslots(const dl_tri *t);      /* tet slots, live or dead */
const int32_t *dl_tri_tets(const dl_tri *t); /* 4 * nslots entries */
const int32_t *dl_tri_nbrs(const dl_tri *t); /* 4 * nslots entries */
const double *dl_tri_xyz(const dl_tri *t);   /* 3 * npoints entries */
int32_t dl_tri_vertex_tet(const dl_tri *t, int32_t v); /* a tet of v, or -1 */

/* Sorts a tet's four vertex ids ascending: the name of the tet whatever
 * rotation of it a slot holds, as copies of a triangulation that took
 * different moves hold different ones. [fails: none] */
void dl_tri_sort_tet(int32_t v[4]);

/* The same for a face's three ids. [fails: none] */
void dl_tri_sort_face(int32_t v[3]);

/* Tets incident to v, into out (capacity cap); returns their count, or
 * -count if cap was too small (out then holds the first cap). Includes
 * infinite tets. [fails: none] */
int dl_tri_star(const dl_tri *t, int32_t v, int32_t *out, int cap);

/* A deep copy of t (outside a transaction), for a thread of its own to
 * work on: the same tets in the same slots, copied on `threads` threads.
 * [fails: oom|internal] */
dl_tri *dl_tri_clone(const dl_tri *t, int threads, dl_err *err);

/* Moves vertex v to p: removal of v, then insertion at p, keeping the id.
 * Returns DL_EGEOM (and changes nothing) when v's link is degenerate
 * (coplanar), so v cannot be removed. [fails: oom|geom|range] */
int dl_tri_move(dl_tri *t, int32_t v, const double p[3], dl_err *err);

/* The two halves of a move. dl_tri_remove takes v out (its id stays
 * reserved) and gives a tet near where it was; dl_tri_insert puts a removed
 * v back at p, walking from hint. Removal fails with DL_EGEOM, changing
 * nothing, when v's link is degenerate. [fails: oom|geom|range] */
int dl_tri_remove(dl_tri *t, int32_t v, int32_t *hint, dl_err *err);
int dl_tri_insert(dl_tri *t, int32_t v, const double p[3], int32_t hint,
                  dl_err *err);

/* Transactions: between begin and commit/rollback every change is logged;
 * rollback restores the exact previous state (same tet slots). The tets
 * created and killed since begin can be listed (killed ones keep their
 * vertices readable through dl_tri_killed_tet until commit/rollback). */
void dl_tri_begin(dl_tri *t);
void dl_tri_commit(dl_tri *t);
void dl_tri_rollback(dl_tri *t);
/* One savepoint inside a transaction: dl_tri_rollback_to_mark undoes what
 * came after the last dl_tri_mark (the repair removes a vertex once, then
 * tries each candidate position from there). */
void dl_tri_mark(dl_tri *t);
void dl_tri_rollback_to_mark(dl_tri *t);
int32_t dl_tri_ncreated(const dl_tri *t);
const int32_t *dl_tri_created(const dl_tri *t); /* live or since killed */
int32_t dl_tri_nkilled(const dl_tri *t);
/* Vertices of the k-th killed tet that existed before begin, or NULL if the
 * k-th killed tet was created within the transaction. */
const int32_t *dl_tri_killed_tet(const dl_tri *t, int32_t k);
int32_t dl_tri_killed_slot(const dl_tri *t, int32_t k);

/* Probing insertions without making them, to score candidate positions:
 * what inserting removed vertices at p[3k..] (k < m <= DL_PROBE_MAX, in
 * that order, walking from hint[k]) would destroy and create, found with t
 * unchanged but for scratch marks. The result is exact when the insertions
 * do not interact (no tet conflicts with two points, no cavity borders
 * another), which is always so for one point: the insertions then destroy
 * each cavity and stand a new tet on each of its boundary faces. Returns 1
 * then; 0 when they may interact (insert for real to know); DL_EGEOM when a
 * point coincides with a vertex. [fails: oom|geom] */
#define DL_PROBE_MAX 8
int dl_tri_probe(dl_tri *t, int m, const double *p, const int32_t *hint);
/* After a probe that returned 1, until t changes: the slots of the tets the
 * insertions would destroy (returns their count); the faces point k's new
 * tets would stand on, as 4s+i (face i of destroyed tet s; the new tet is
 * that face and the point); is slot s among the destroyed? */
int32_t dl_tri_probe_dead(const dl_tri *t, const int32_t **slots);
const int32_t *dl_tri_probe_faces(const dl_tri *t, int k, int32_t *n);
int dl_tri_probe_hit(const dl_tri *t, int32_t s);
/* Was slot s created in the open transaction? [fails: none] */
int dl_tri_fresh(const dl_tri *t, int32_t s);

/* Replaying on one copy of a triangulation a change made on another (the
 * same vertices, other slots): the nk live tets with the vertex sets
 * kill[4k..4k+3] (each ascending, so DL_VINF first) die, and nc tets with
 * the vertices make[4k..4k+3] (in tet order) take their place, in slots
 * out[k]. The tets to kill are found by a flood from the tets of the
 * vertices seeds[0..nseed) (those the change moved) through each other.
 * Positions are the caller's (dl_tri_place), and the new tets must be
 * Delaunay among themselves: only the faces where they meet the rest are
 * tested. Nothing changes when a tet to kill is not found or the new tets
 * do not fill its hole face to face (DL_EINTERNAL), or when a face where
 * they meet the rest is not locally Delaunay (DL_EGEOM: the other copy
 * changed something this one did not). Inside a transaction the change is
 * logged as any other. [fails: oom|geom|internal] */
int dl_tri_replace(dl_tri *t, int32_t nk, const int32_t *kill, int32_t nc,
                   const int32_t *make, int nseed, const int32_t *seeds,
                   int32_t *out);
/* Sets vertex v's position and nothing else, for dl_tri_replace.
 * [fails: oom (logging, inside a transaction)] */
int dl_tri_place(dl_tri *t, int32_t v, const double p[3]);

/* Checks the invariants: neighbour symmetry, face agreement, positive
 * orientation of finite tets, vertex-tet map; with full != 0 also local
 * Delaunay of every interior face. The message names the first violation.
 * [fails: internal] */
int dl_tri_check(const dl_tri *t, int full, dl_err *err);

#endif
