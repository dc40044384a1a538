/* orient.c: see orient.h. */
#include "orient.h"

#include <stddef.h>

#include "predicates.h"

int64_t dlj_mesh_orient(dl_mesh *m)
{
    int64_t swapped = 0;
    for (int32_t t = 0; t < m->nt; t++) {
        double p[4][3];
        for (int k = 0; k < 4; k++)
            dl_mesh_vertex(m, t, k, p[k]);
        if (dl_orient3d(p[0], p[1], p[2], p[3]) >= 0)
            continue;
        int32_t *v = m->tet + 4 * (int64_t)t;
        int32_t tv = v[2];
        v[2] = v[3];
        v[3] = tv;
        if (m->periodic && m->offset != NULL) {
            int8_t *o = m->offset + 12 * (int64_t)t;
            for (int j = 0; j < 3; j++) {
                int8_t to = o[6 + j];
                o[6 + j] = o[9 + j];
                o[9 + j] = to;
            }
        }
        swapped++;
    }
    return swapped;
}
