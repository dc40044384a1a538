/* tetgen_bridge.h: TetGen as an independent Delaunay oracle (tests, bench).
 * Only tetgen_bridge.cpp touches C++; everything else sees this C interface.
 * TetGen crashes on degenerate input, so call it on validated points only
 * (finite, no duplicates, not all coplanar). */
#ifndef DL_TETGEN_BRIDGE_H
#define DL_TETGEN_BRIDGE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* TetGen's plain Delaunay tetrahedralization of np points xyz[3*np] (not
 * retained). On success *tets is a new malloc'd array of 4 * *nt input
 * indices (0-based, every tet positively oriented in desliver's convention:
 * det[b-a; c-a; d-a] > 0), to be freed with free(); *seconds (may be NULL)
 * receives the wall time of TetGen's call alone. Returns 0, or -1 when
 * TetGen failed or ran out of memory (with *tets = NULL, *nt = 0). */
int tg_delaunay(const double *xyz, int32_t np, int32_t **tets, int32_t *nt,
                double *seconds);

/* Periodic Delaunay triangulation of S0 + Z^3 scaled by box, built from
 * TetGen on the points plus their translated copies within a margin of the
 * cell, the margin grown until every kept tet's circumsphere lies inside
 * the copied region. Output in desliver's periodic form (core/mesh.h):
 * tets[4*nt] point indices, offs[12*nt] translations in -1..1, each
 * periodic tet once, in the copy where its vertex of smallest index has
 * offset 0, positively oriented. Copies sit at xyz + k*box computed in
 * double, as dl_mesh_vertex does. Both arrays malloc'd, freed by the
 * caller. Returns 0, -1 on failure (TetGen, memory, or a set too sparse
 * for a margin of one whole cell). Meant for test-sized sets. */
int tg_periodic_delaunay(const double *xyz, int32_t np, const double box[3],
                         int32_t **tets, int8_t **offs, int32_t *nt);

/* The points of TetGen's own quality mesh of the unit cube [0,1]^3
 * (switches pq1.2a<max_volume>: radius-edge ratio at most 1.2, no tet
 * above max_volume), as a mesh generator hands them to a user: the points
 * on the cube's faces lie exactly on them, and nothing stops slivers. On
 * success *xyz is a new malloc'd array of 3 * *np coordinates. Returns 0,
 * or -1 when TetGen failed or ran out of memory (*xyz = NULL, *np = 0). */
int tg_quality_cube(double max_volume, double **xyz, int32_t *np);

#ifdef __cplusplus
}
#endif

#endif
