/* json_out.h: writing desliver's JSON wire format, streamed to a FILE*
 * (no DOM: a 1M-point mesh is printed number by number). Doubles print with
 * %.17g, so reading them back gives the same bits; counts print as
 * integers. JSON has no infinity: a non-finite value (the radius-edge ratio
 * of a flat tet is +inf) is written as null. The layout is documented in
 * api/openapi.yaml; readers must not depend on the whitespace. */
#ifndef DLJ_JSON_OUT_H
#define DLJ_JSON_OUT_H

#include <stdint.h>
#include <stdio.h>

#include "clean.h"
#include "err.h"
#include "mesh.h"
#include "quality.h"

/* A point set, as `desliver gen` writes it:
 * {"points": [...], "periodic": b, "box": [lx,ly,lz]}. [fails: io] */
int dlj_write_points(FILE *f, const double *xyz, int32_t np, int periodic,
                     const double box[3], dl_err *err);

/* A mesh: points, tetrahedra, offsets (periodic only), periodic, box.
 * [fails: io] */
int dlj_write_mesh(FILE *f, const dl_mesh *m, dl_err *err);

/* The output of dl_clean: the mesh, then "quality": {"before": Q,
 * "after": Q}, max_impact_used, moved_points, peeled, repair_rounds,
 * repair_moves, repair_pair_moves, threads, timings {phase: seconds, ..., "total"}.
 * [fails: io] */
int dlj_write_result(FILE *f, const dl_result *r, dl_err *err);

/* The same object without the mesh arrays (the service's report).
 * [fails: io] */
int dlj_write_report(FILE *f, const dl_result *r, dl_err *err);

/* One quality object Q, followed by a newline: {"tets": n, "min_dihedral":
 * {"min","max","mean"}, "max_dihedral", "sigma", "sigma_normalized",
 * "radius_edge", "below": {"5": n, ...}, "histograms": {"min_dihedral":
 * {"bin_width", "lo", "counts"}, "sigma_normalized", "radius_edge"}}.
 * The last bin of sigma_normalized and radius_edge also holds the values
 * beyond it. [fails: io] */
int dlj_write_quality(FILE *f, const dl_quality *q, dl_err *err);

#endif
