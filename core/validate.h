/* validate.h: geometric checks of a point set before any triangulation, so
 * that bad input is refused with a message instead of reaching a kernel.
 * Messages name the offending points, e.g. "points[12] and points[40] are
 * duplicates" or "points[3][1] = nan: not a finite number". */
#ifndef DL_VALIDATE_H
#define DL_VALIDATE_H

#include <stdint.h>

#include "err.h"

/* Checks: np >= 4; every coordinate finite with |x| <= DL_COORD_MAX and,
 * when nonzero, |x| >= DL_COORD_MIN (the exact predicates need both);
 * periodic points in [0, box[j]); no two points equal (nor closer than
 * 1e-12 of the bounding-box diagonal); not all collinear or coplanar.
 * O(n log n). [fails: input|geom|oom] */
int dl_validate_points(const double *xyz, int32_t np, int periodic,
                       const double box[3], dl_err *err);

#endif
