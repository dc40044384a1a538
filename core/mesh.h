/* mesh.h: the plain mesh that crosses the core's boundary (input to stats,
 * output of clean). Structure of arrays, 0-based int32 indices.
 * Conventions:
 *  - every tet is positively oriented: dl_orient3d(v0,v1,v2,v3) > 0 where v_k
 *    is the position of vertex k (with its periodic offset applied);
 *  - periodic meshes stand for S0 + Z^3 scaled by box: vertex k of tet t sits
 *    at xyz[3*tet[4t+k] + j] + offset[12t+3k+j] * box[j]; each periodic tet is
 *    listed once, in the copy where its vertex of smallest index has offset 0.
 */
#ifndef DL_MESH_H
#define DL_MESH_H

#include <stdint.h>

#include "err.h"

typedef struct dl_mesh {
    int32_t np;       /* number of points */
    double *xyz;      /* 3*np coordinates, owned */
    int32_t nt;       /* number of tetrahedra */
    int32_t *tet;     /* 4*nt vertex indices, owned */
    int8_t *offset;   /* 12*nt periodic offsets (-1, 0, 1), owned; NULL when
                         bounded */
    int periodic;     /* 1: periodic in box, 0: bounded */
    double box[3];    /* periodic cell sizes (1,1,1 for the unit cube) */
} dl_mesh;

/* Frees the arrays and zeroes the struct; accepts NULL. [fails: none] */
void dl_mesh_free(dl_mesh *m);

/* Position of vertex k of tet t into p[3], offsets applied. [fails: none] */
void dl_mesh_vertex(const dl_mesh *m, int32_t t, int k, double p[3]);

/* Checks indices (range, no repeated vertex in a tet) and, for periodic
 * meshes, that offsets are in -1..1; the message names the first bad entry,
 * e.g. "tetrahedra[17][2] = 9001: index out of range (n_points = 5000)".
 * [fails: input] */
int dl_mesh_validate(const dl_mesh *m, dl_err *err);

/* Puts every tet in a canonical rotation (an even permutation, so the
 * orientation stays) and the tets in ascending order of their vertices: the
 * same bytes for the same tets, whatever order they came in, and whatever
 * the number of threads it runs on. [fails: oom] */
int dl_mesh_sort(dl_mesh *m, int threads);

#endif
