/* mesh.c: the plain mesh that crosses the core's boundary (mesh.h):
 * freeing, vertex positions with periodic offsets, and the index checks that
 * every mesh from outside passes before any geometry touches it. */
#include "mesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void dl_mesh_free(dl_mesh *m)
{
    if (m == NULL)
        return;
    free(m->xyz);
    free(m->tet);
    free(m->offset);
    memset(m, 0, sizeof *m);
}

void dl_mesh_vertex(const dl_mesh *m, int32_t t, int k, double p[3])
{
    const double *x = m->xyz + 3 * (int64_t)m->tet[4 * (int64_t)t + k];
    if (m->periodic && m->offset != NULL) {
        const int8_t *o = m->offset + 12 * (int64_t)t + 3 * k;
        for (int j = 0; j < 3; j++)
            p[j] = x[j] + (double)o[j] * m->box[j];
    } else {
        for (int j = 0; j < 3; j++)
            p[j] = x[j];
    }
}

/* Counts and arrays are consistent with each other. */
static int check_shape(const dl_mesh *m, dl_err *err)
{
    if (m->np < 0)
        return dl_err_set(err, DL_EINPUT, "n_points = %d: must not be "
                          "negative", (int)m->np);
    if (m->nt < 0)
        return dl_err_set(err, DL_EINPUT, "n_tetrahedra = %d: must not be "
                          "negative", (int)m->nt);
    if (m->np > 0 && m->xyz == NULL)
        return dl_err_set(err, DL_EINPUT, "points: missing (n_points = %d)",
                          (int)m->np);
    if (m->nt > 0 && m->tet == NULL)
        return dl_err_set(err, DL_EINPUT, "tetrahedra: missing "
                          "(n_tetrahedra = %d)", (int)m->nt);
    if (!m->periodic)
        return DL_OK;
    for (int j = 0; j < 3; j++)
        if (!(m->box[j] > 0.0 && isfinite(m->box[j])))
            return dl_err_set(err, DL_EINPUT, "box[%d] = %.17g: must be "
                              "positive and finite", j, m->box[j]);
    if (m->nt > 0 && m->offset == NULL)
        return dl_err_set(err, DL_EINPUT, "offsets: missing for a periodic "
                          "mesh (n_tetrahedra = %d)", (int)m->nt);
    return DL_OK;
}

/* Tet t: indices in range and pairwise distinct; periodic offsets in
 * -1..1. A periodic tet with two copies of one point is refused too: such a
 * triangulation is not a simplicial complex on the torus. */
static int check_tet(const dl_mesh *m, int32_t t, dl_err *err)
{
    const int32_t *v = m->tet + 4 * (int64_t)t;
    for (int k = 0; k < 4; k++) {
        if (v[k] < 0 || v[k] >= m->np)
            return dl_err_set(err, DL_EINPUT, "tetrahedra[%d][%d] = %d: "
                              "index out of range (n_points = %d)", (int)t,
                              k, (int)v[k], (int)m->np);
        for (int i = 0; i < k; i++)
            if (v[i] == v[k])
                return dl_err_set(err, DL_EINPUT, "tetrahedra[%d][%d] = %d:"
                                  " repeats tetrahedra[%d][%d]", (int)t, k,
                                  (int)v[k], (int)t, i);
    }
    if (!m->periodic)
        return DL_OK;
    const int8_t *o = m->offset + 12 * (int64_t)t;
    for (int k = 0; k < 12; k++)
        if (o[k] < -1 || o[k] > 1)
            return dl_err_set(err, DL_EINPUT, "offsets[%d][%d][%d] = %d: "
                              "must be -1, 0 or 1", (int)t, k / 3, k % 3,
                              (int)o[k]);
    return DL_OK;
}

int dl_mesh_validate(const dl_mesh *m, dl_err *err)
{
    if (m == NULL)
        return dl_err_set(err, DL_EINPUT, "mesh: missing");
    int rc = check_shape(m, err);
    if (rc != DL_OK)
        return rc;
    for (int32_t t = 0; t < m->nt; t++) {
        rc = check_tet(m, t, err);
        if (rc != DL_OK)
            return rc;
    }
    return DL_OK;
}
