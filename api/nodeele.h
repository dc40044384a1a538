/* nodeele.h: TetGen .node and .ele files.
 * .node: "<n> 3 <n_attributes> <0|1 boundary marker>", then one line per
 * point "<index> <x> <y> <z> [attributes] [marker]"; the first index is the
 * base (0 or 1) and the indices are consecutive. .ele: "<n> <4|10>
 * <n_attributes>", then "<index> <v1> ... <v4> [...] [attributes]" with node
 * indices in the .node file's base. '#' starts a comment; blank lines are
 * skipped.
 * Periodic meshes (desliver's extension, invisible to TetGen, which skips
 * comments): both files carry the comment line
 *     # desliver periodic box LX LY LZ
 * and the .ele has 12 attributes per tet, the offsets ox oy oz of its four
 * vertices in order, so vertex k sits at node + offset_k * box.
 * Messages name the line: "line 7: point index 9, expected 6". */
#ifndef DLJ_NODEELE_H
#define DLJ_NODEELE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "err.h"
#include "mesh.h"

/* Parses .node text into m (points only: nt = 0; periodic and box from the
 * desliver comment, else bounded with box 1,1,1); *base receives the first
 * index. m is freed with dl_mesh_free; on failure it is zeroed.
 * [fails: oom|input|range] */
int dlj_parse_node(const char *text, size_t len, dl_mesh *m, int *base,
                   dl_err *err);

/* Parses .ele text into m->tet (and m->offset when periodic), for the
 * m->np points already in m, whose .node file had index base `base`.
 * A periodic comment in the .ele makes m periodic if the .node did not.
 * 10-node tets keep their 4 corners. [fails: oom|input|range] */
int dlj_parse_ele(const char *text, size_t len, int base, dl_mesh *m,
                  dl_err *err);

/* The same, reading the file at path ("-": standard input).
 * [fails: oom|input|range|io] */
int dlj_read_node_file(const char *path, dl_mesh *m, int *base,
                       dl_err *err);
int dlj_read_ele_file(const char *path, int base, dl_mesh *m, dl_err *err);

/* Writes np points as a 0-based .node file (with the periodic comment when
 * periodic). [fails: io] */
int dlj_write_node(FILE *f, const double *xyz, int32_t np, int periodic,
                   const double box[3], dl_err *err);

/* Writes the tets of m as a 0-based .ele file; periodic meshes get the
 * comment and the 12 offset attributes. [fails: io] */
int dlj_write_ele(FILE *f, const dl_mesh *m, dl_err *err);

#endif
