/* check.h: independent checkers of desliver's output, for the tests.
 * They share nothing with core/ beyond the dl_mesh struct layout: exact
 * signs come from the oracle's own GMP predicates (exact.h), volumes and
 * angles from long double. Every checker returns the number of violations
 * it found (0: pass) or -1 when it could not run (out of memory), and
 * describes the first violation in msg (CHK_MSG bytes, may be NULL).
 * Periodic positions are xyz + offset * box evaluated in double, the
 * convention of core/mesh.h. All checkers but chk_orientation assume valid
 * indices and offsets (chk_orientation passed); chk_delaunay ensures it. */
#ifndef DL_ORACLE_CHECK_H
#define DL_ORACLE_CHECK_H

#include <stdint.h>

#include "mesh.h"

#define CHK_MSG 256

/* chk_faces / chk_delaunay flag: the bounded mesh must be a triangulation
 * of the convex hull of ALL its points (hull surface closed, locally
 * convex, connected, every point a vertex). Leave it off for peeled
 * meshes. */
#define CHK_HULL 1

/* Indices in range and distinct per tet, periodic offsets in -1..1, and
 * every tet positively oriented, exactly. */
long chk_orientation(const dl_mesh *m, char *msg);

/* Bounded: every face in one or two tets, two with opposite orientations;
 * with CHK_HULL also the hull checks above. Periodic: every face (up to
 * translation) in exactly two tets with opposite orientations, no tet
 * listed twice up to translation, each tet in its canonical copy (vertex
 * of smallest index at offset 0). */
long chk_faces(const dl_mesh *m, int flags, char *msg);

/* The tet across face i of tet t (the face opposite vertex i) into
 * nbr[4t + i], -1 on the boundary or when the face is in more than two
 * tets; faces matched as chk_faces matches them. Returns 0, or -1 when out
 * of memory. */
int chk_face_neighbours(const dl_mesh *m, int32_t *nbr);

/* Every tet volume > 0 and their sum equal, to 1e-9 relative, to the
 * volume enclosed by the boundary faces (divergence theorem; bounded) or
 * to box[0]*box[1]*box[2] (periodic). Sum and reference into *sum, *ref
 * (either may be NULL). */
long chk_volume(const dl_mesh *m, double *sum, double *ref, char *msg);

/* No point (periodic: no translated copy of a point) strictly inside any
 * tet's circumsphere, decided exactly; candidates come from a uniform grid,
 * so it runs in about O(nt). Points on a sphere are allowed. */
long chk_empty_sphere(const dl_mesh *m, char *msg);

/* All of the above (flags as chk_faces); msg from the first failing one. */
long chk_delaunay(const dl_mesh *m, int flags, char *msg);

/* N(p): nearest-neighbour distance of every point among the others
 * (periodic: torus distance, the point's own copies included) into
 * nn[np]. Grid search. Returns 0 or -1 (memory, or np < 2). */
int chk_nn(const double *xyz, int32_t np, int periodic, const double box[3],
           double *nn);

/* |moved_p - orig_p| <= phi * N(p) for every p (periodic: torus distance),
 * N from chk_nn on orig, with a relative slack of 1e-12 for the rounding
 * of both sides. The largest |moved - orig| / N into *max_ratio (may be
 * NULL). */
long chk_impact(const double *orig, const double *moved, int32_t np,
                int periodic, const double box[3], double phi,
                double *max_ratio, char *msg);

/* Compares two tet lists as sets (vertex order ignored; periodic: offsets
 * compared up to translation, offs NULL when bounded). Tets of A missing
 * from B into *only_a, of B missing from A into *only_b (either may be
 * NULL). Returns only_a + only_b, or -1. */
long chk_compare_tets(const int32_t *ta, const int8_t *oa, int32_t na,
                      const int32_t *tb, const int8_t *ob, int32_t nb,
                      long *only_a, long *only_b, char *msg);

/* Smallest dihedral angle of tet abcd in degrees (long double, from face
 * normals; 0 when flat). */
double chk_tet_min_dihedral(const double *a, const double *b, const double *c,
                            const double *d);

/* Smallest dihedral angle over the mesh (offsets applied); the tet that
 * has it into *worst (may be NULL). 90 for an empty mesh. */
double chk_min_dihedral(const dl_mesh *m, int32_t *worst);

/* Position of vertex k of tet t (offsets applied, as core/mesh.h). */
void chk_vertex(const dl_mesh *m, int32_t t, int k, double p[3]);

#endif
