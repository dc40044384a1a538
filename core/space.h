/* space.h: the triangulated point space the engine works in.
 * Bounded: the points themselves. Periodic (S0 + Z^3 scaled by box): the
 * points plus translated copies of those within a margin of the cell; a tet
 * is "kept" when one of its vertices lies in the cell, and the triangulation
 * is trusted only when every kept tet's circumball lies inside the covered
 * region (cell grown by the margin), which makes every kept tet Delaunay for
 * the infinite periodic set. Vertex v < n is original point v; copies follow,
 * each with its original and its offset. Moving a point moves its copies. */
#ifndef DL_SPACE_H
#define DL_SPACE_H

#include <stdint.h>

#include "delaunay.h"
#include "err.h"
#include "mesh.h"

typedef struct dl_space {
    int periodic;
    double box[3];
    int32_t n;          /* original points */
    int32_t nv;         /* vertices of tri: n + copies */
    int32_t *orig;      /* nv: original of each vertex */
    int8_t *off;        /* 3*nv: offset of each vertex (0 for originals) */
    int32_t *cstart;    /* n+1: copies of point i are clist[cstart[i]..] */
    int32_t *clist;
    double margin;      /* periodic: width of the copied layer */
    dl_tri *tri;
    uint64_t seed;
    int threads;        /* for the scans over every tet (margin check) */
    const int32_t *label; /* n: the caller's index of each original point
                             (borrowed; NULL: identity). Canonical copies and
                             exports use these indices. */
} dl_space;

/* Builds the space for points xyz[3n] (validated by the caller). Periodic
 * sets grow the margin until the triangulation is trusted; a set too sparse
 * for a simplicial complex on the torus (a circumradius of a quarter of the
 * smallest box side or more) fails with DL_EGEOM. The checks over every
 * tet run on `threads` threads (the result does not depend on it).
 * [fails: oom|geom|range] */
int dl_space_build(dl_space *s, const double *xyz, int32_t n, int periodic,
                   const double box[3], uint64_t seed, int threads,
                   dl_err *err);

/* Builds s anew for moved points xyz[3 s->n], with the same point count,
 * kind, box, threads and labels, into the arrays of s's triangulation: a
 * 1M-point build into fresh memory spends a tenth of its time having the
 * kernel zero the pages. The result is that of dl_space_build, slot for
 * slot. On failure s holds a freeable space. [fails: oom|geom|range] */
int dl_space_rebuild(dl_space *s, const double *xyz, uint64_t seed,
                     dl_err *err);

/* The last build before the repair is done: frees what only another
 * build would use (the kernel's spare arrays), as the repair needs the
 * memory for its copies. dl_space_rebuild ends with it. [fails: none] */
void dl_space_settle(dl_space *s);

void dl_space_free(dl_space *s);

/* Is tet slot t (live, finite) a kept tet? [fails: none] */
int dl_space_kept(const dl_space *s, int32_t t);

/* Is tet slot t the canonical copy of its periodic tet (kept, and its
 * vertex of smallest original index has offset 0)? Bounded: every finite
 * tet. [fails: none] */
int dl_space_canonical(const dl_space *s, int32_t t);


/* Smallest dihedral angle (degrees) of live finite tet slot t, from the
 * current positions; the same bits whichever rotation of the tet the slot
 * holds. [fails: none] */
double dl_space_min_dihedral(const dl_space *s, int32_t t);
/* The same for the tet with vertices tv, vertex apex read at `at` instead
 * of its place in the triangulation (a tet an insertion would create). */
double dl_space_min_dihedral_of(const dl_space *s, const int32_t tv[4],
                                int32_t apex, const double at[3]);

/* dl_tet_dihedrals_clear for the same tet, read as dl_space_min_dihedral_of
 * reads it: 1 when that tet's min dihedral is certainly above the bar whose
 * squared sine is s2. [fails: none] */
int dl_space_dihedrals_clear(const dl_space *s, const int32_t tv[4],
                             int32_t apex, const double at[3], double s2);

/* A copy of s with a triangulation of its own (a deep copy) that borrows
 * everything else from s, which must outlive it; for a thread that moves
 * points in its own copy. Free it with dl_space_free_copy. [fails: oom] */
int dl_space_copy(const dl_space *s, dl_space *out, dl_err *err);
void dl_space_free_copy(dl_space *s);

/* Circumcentre and squared radius (floating point) of the finite tet with
 * vertices v, the same bits in whatever order v lists them; 0 for a flat
 * tet. [fails: none] */
int dl_space_circumball(const dl_space *s, const int32_t v[4], double ctr[3],
                        double *r2);

/* A point has at most 7 copies (a corner of the cell), plus itself. */
#define DL_MAX_COPIES 8

/* The halves of a move, for trying several positions after one removal:
 * remove point i and its copies (hints receive tets near each), then insert
 * them at p (copies at p plus their offsets). [fails: oom|geom] */
int dl_space_remove(dl_space *s, int32_t i, int32_t hints[DL_MAX_COPIES],
                    dl_err *err);
int dl_space_insert(dl_space *s, int32_t i, const double p[3],
                    const int32_t hints[DL_MAX_COPIES], dl_err *err);

/* Probes (dl_tri_probe) the insertion of removed point i at p and of its
 * copies at their offsets, without making it: returns the number m of
 * vertices probed (ids[k] placed at at[3k..], point k of the probe) when
 * the probe is exact, 0 when the insertion must be made to be known,
 * DL_EGEOM when a vertex would coincide with another. [fails: oom|geom] */
int dl_space_probe(dl_space *s, int32_t i, const double p[3],
                   const int32_t hints[DL_MAX_COPIES],
                   int32_t ids[DL_MAX_COPIES], double at[3 * DL_MAX_COPIES]);

/* Moves point i (and its copies) to p. DL_EGEOM, with nothing changed
 * beyond what a transaction can roll back, when a vertex cannot be moved.
 * [fails: oom|geom] */
int dl_space_move(dl_space *s, int32_t i, const double p[3], dl_err *err);

/* Replays on s a change made on another copy of it (dl_space_copy): the
 * points pts[0..npts) (npts <= DL_REPLAY_POINTS) go to xyz[3k..] with
 * their copies, and the tets change as dl_tri_replace says, the moved
 * vertices its seeds. That is cheaper than making the moves again, which
 * would compute what the other copy found already. When the tets do not
 * hold here (DL_EGEOM, DL_EINTERNAL: the copies differ where the change
 * is) nothing changes, and the moves must be made instead. Outside a
 * transaction, a failure for memory leaves s broken. [fails: oom|geom|
 * internal] */
#define DL_REPLAY_POINTS 2
int dl_space_replay(dl_space *s, int npts, const int32_t *pts,
                    const double *xyz, int32_t nk, const int32_t *kill,
                    int32_t nc, const int32_t *make, int32_t *out);

/* Bounded: is slot t an infinite tet? Then f receives the three vertices
 * of its hull facet and *behind the finite tet on the other side of it.
 * [fails: none] */
int dl_space_hull_facet(const dl_space *s, int32_t t, int32_t f[3],
                        int32_t *behind);

/* Bounded: per point, bit a of fix[i] set when point i shares coordinate
 * a with every hull facet around it, i.e. it lies on axis-aligned faces of
 * the hull (a face of a box: one bit, an edge: two, a corner: three); 0
 * for interior points and for points on any facet that is not axis-aligned.
 * *npinned counts the points with a bit. [fails: oom] */
int dl_space_hull_axes(const dl_space *s, uint8_t *fix, int32_t *npinned);

/* Re-checks that the periodic triangulation is trusted (margin) and not too
 * sparse. [fails: geom] */
int dl_space_verify(const dl_space *s, dl_err *err);

/* Exports the canonical tets (skipping slots with skip[t] != 0 when skip is
 * non-NULL) with the current positions of the originals. [fails: oom] */
int dl_space_export(const dl_space *s, const uint8_t *skip, dl_mesh *out,
                    dl_err *err);

#endif
