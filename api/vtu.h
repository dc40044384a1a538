/* vtu.h: VTK XML UnstructuredGrid files (.vtu, ASCII), for ParaView.
 * Written: points (%.17g), tets (VTK_TETRA = 10), CellData "min_dihedral"
 * (degrees) and "sigma_normalized" per tet, PointData "displacement"
 * (p' - p) when the original points are given.
 * Periodic meshes are written unwrapped, so a viewer shows the tets where
 * they are: vertex v < np is point v itself, and every (point, non-zero
 * offset) pair that some tet uses gets one more vertex at point + offset *
 * box. PointData "desliver_point" (the point of each vertex) and
 * "desliver_offset", and FieldData "desliver_box", let the reader restore
 * the periodic mesh exactly.
 * The reader accepts ASCII DataArrays only and tetrahedral cells only;
 * messages name the line. */
#ifndef DLJ_VTU_H
#define DLJ_VTU_H

#include <stddef.h>
#include <stdio.h>

#include "err.h"
#include "mesh.h"

/* Writes m; orig: the original points (3 * m->np doubles) for the
 * displacement, or NULL for none. [fails: oom|io] */
int dlj_write_vtu(FILE *f, const dl_mesh *m, const double *orig,
                  dl_err *err);

/* Parses .vtu text into m (freed with dl_mesh_free; zeroed on failure).
 * Files without the desliver periodic arrays give a bounded mesh.
 * [fails: oom|input|range] */
int dlj_parse_vtu(const char *text, size_t len, dl_mesh *m, dl_err *err);

/* The same, reading the file at path ("-": standard input).
 * [fails: oom|input|range|io] */
int dlj_read_vtu_file(const char *path, dl_mesh *m, dl_err *err);

#endif
