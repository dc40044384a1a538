/* orient.h: normalising the orientation of meshes read from foreign files,
 * whose tets may follow the opposite convention to desliver's
 * (dl_orient3d > 0, offsets applied; see mesh.h). */
#ifndef DLJ_ORIENT_H
#define DLJ_ORIENT_H

#include <stdint.h>

#include "mesh.h"

/* Makes every tet of m positively oriented by swapping its last two
 * vertices (and their offsets) where it is negative; flat tets stay as they
 * are. m must be valid (dl_mesh_validate). Returns the number of tets
 * swapped. [fails: none] */
int64_t dlj_mesh_orient(dl_mesh *m);

#endif
