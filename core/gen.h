/* gen.h: deterministic test point sets (same seed, same points, any machine).
 * Points fill the unit cube [0,1)^3 (scaled by box when periodic); n is the
 * requested count, the actual count is returned in *np_out (grids round n to
 * the nearest cube k^3; Poisson-disk stops when the cube is full). */
#ifndef DL_GEN_H
#define DL_GEN_H

#include <stdint.h>

#include "err.h"

typedef enum { DL_GEN_GRID, DL_GEN_JITTERED, DL_GEN_POISSON, DL_GEN_UNIFORM,
               DL_GEN_BOX } dl_gen_kind;

/* Parses "grid", "jittered", "poisson", "uniform", "box". [fails: input] */
int dl_gen_kind_parse(const char *name, dl_gen_kind *kind, dl_err *err);

/* Generates about n points into a new array *xyz (3 * *np_out doubles,
 * caller frees with free()). jitter: for JITTERED, the displacement of each
 * grid point as a fraction of the cell (default 0.3), uniform in a cube of
 * that half-width. Periodic sets are wrapped into [0,1)^3; bounded ones stay
 * inside [0,1]^3 as generated. BOX (bounded only) is a box as CAD models
 * give it: grid points i/k, i = 0..k, jittered likewise except that
 * coordinates 0 and 1 stay, so faces, edges and corners of the unit cube
 * are sampled exactly; n rounds to the nearest (k+1)^3. [fails: oom|input] */
int dl_gen_points(dl_gen_kind kind, int64_t n, double jitter, int periodic,
                  uint64_t seed, double **xyz, int32_t *np_out, dl_err *err);

#endif
