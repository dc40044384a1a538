/* space.c: bounded and periodic point spaces; see space.h. */
#include "space.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "parallel.h"
#include "quality.h"

static int oom(dl_err *err)
{
    return dl_err_set(err, DL_ENOMEM, "out of memory building the space");
}

void dl_space_free(dl_space *s)
{
    if (s == NULL)
        return;
    free(s->orig);
    free(s->off);
    free(s->cstart);
    free(s->clist);
    dl_tri_free(s->tri);
    memset(s, 0, sizeof *s);
}

/* Mean spacing of n points in the box: the unit of the margin. */
static double spacing(const dl_space *s)
{
    return cbrt(s->box[0] * s->box[1] * s->box[2] / (double)s->n);
}

/* Lays out originals then copies within the margin; fills xyz (3*nv). */
static int make_copies(dl_space *s, const double *xyz, double **out)
{
    int64_t cap = s->n, nv = s->n;
    double *p = malloc((size_t)cap * 3 * sizeof *p);
    int32_t *orig = malloc((size_t)cap * sizeof *orig);
    int8_t *off = calloc((size_t)cap * 3, 1);
    int32_t *cstart = malloc(((size_t)s->n + 1) * sizeof *cstart);
    if (!p || !orig || !off || !cstart)
        goto fail;
    memcpy(p, xyz, (size_t)s->n * 3 * sizeof *p);
    for (int32_t i = 0; i < s->n; i++)
        orig[i] = i;
    for (int32_t i = 0; i < s->n && s->periodic; i++) {
        cstart[i] = (int32_t)(nv - s->n);
        const double *q = xyz + 3 * (size_t)i;
        for (int o = 0; o < 27; o++) {
            int d[3] = {o % 3 - 1, o / 3 % 3 - 1, o / 9 - 1};
            if (d[0] == 0 && d[1] == 0 && d[2] == 0)
                continue;
            double c[3];
            int inside = 1;
            for (int j = 0; j < 3 && inside; j++) {
                c[j] = q[j] + d[j] * s->box[j];
                inside = c[j] >= -s->margin && c[j] < s->box[j] + s->margin;
            }
            if (!inside)
                continue;
            if (nv == cap) {
                cap *= 2;
                double *np_ = realloc(p, (size_t)cap * 3 * sizeof *p);
                if (np_) p = np_;
                int32_t *no = realloc(orig, (size_t)cap * sizeof *orig);
                if (no) orig = no;
                int8_t *nf = realloc(off, (size_t)cap * 3);
                if (nf) off = nf;
                if (!np_ || !no || !nf)
                    goto fail;
            }
            memcpy(p + 3 * nv, c, sizeof c);
            orig[nv] = i;
            for (int j = 0; j < 3; j++)
                off[3 * nv + j] = (int8_t)d[j];
            nv++;
        }
    }
    if (nv > INT32_MAX / 2)
        goto fail;
    cstart[s->n] = (int32_t)(nv - s->n);
    if (!s->periodic)
        memset(cstart, 0, ((size_t)s->n + 1) * sizeof *cstart);
    s->nv = (int32_t)nv;
    s->orig = orig;
    s->off = off;
    s->cstart = cstart;
    *out = p;
    return DL_OK;
fail:
    free(p);
    free(orig);
    free(off);
    free(cstart);
    return DL_ENOMEM;
}

static int index_copies(dl_space *s)
{
    int32_t nc = s->nv - s->n;
    s->clist = malloc((size_t)(nc > 0 ? nc : 1) * sizeof *s->clist);
    if (s->clist == NULL)
        return DL_ENOMEM;
    /* copies were appended point by point, so they are already grouped */
    for (int32_t k = 0; k < nc; k++)
        s->clist[k] = s->n + k;
    return DL_OK;
}

int dl_space_kept(const dl_space *s, int32_t t)
{
    const int32_t *v = dl_tri_tets(s->tri) + 4 * (size_t)t;
    if (v[0] == DL_DEAD)
        return 0;
    for (int k = 0; k < 4; k++)
        if (v[k] == DL_VINF)
            return 0;
    if (!s->periodic)
        return 1;
    return v[0] < s->n || v[1] < s->n || v[2] < s->n || v[3] < s->n;
}

static inline int32_t label_of(const dl_space *s, int32_t i)
{
    return s->label != NULL ? s->label[i] : i;
}

int dl_space_canonical(const dl_space *s, int32_t t)
{
    if (!dl_space_kept(s, t))
        return 0;
    if (!s->periodic)
        return 1;
    const int32_t *v = dl_tri_tets(s->tri) + 4 * (size_t)t;
    int best = 0;
    for (int k = 1; k < 4; k++)
        if (label_of(s, s->orig[v[k]]) < label_of(s, s->orig[v[best]]))
            best = k;
    return v[best] < s->n;
}

double dl_space_min_dihedral(const dl_space *s, int32_t t)
{
    return dl_space_min_dihedral_of(s, dl_tri_tets(s->tri) + 4 * (size_t)t,
                                    DL_DEAD, NULL);
}

double dl_space_min_dihedral_of(const dl_space *s, const int32_t tv[4],
                                int32_t apex, const double at[3])
{
    /* in ascending vertex order: the rounding then depends on the tet, not
     * on which of its rotations its slot holds (copies of the
     * triangulation made by different moves hold different ones) */
    int32_t v[4];
    memcpy(v, tv, sizeof v);
    dl_tri_sort_tet(v);
    const double *x = dl_tri_xyz(s->tri), *q[4];
    for (int k = 0; k < 4; k++)
        q[k] = v[k] == apex ? at : x + 3 * (size_t)v[k];
    return dl_tet_min_dihedral(q[0], q[1], q[2], q[3]);
}

int dl_space_dihedrals_clear(const dl_space *s, const int32_t tv[4],
                             int32_t apex, const double at[3], double s2)
{
    /* the answer is certain, so it does not depend on the vertex order */
    const double *x = dl_tri_xyz(s->tri), *q[4];
    for (int k = 0; k < 4; k++)
        q[k] = tv[k] == apex ? at : x + 3 * (size_t)tv[k];
    return dl_tet_dihedrals_clear(q[0], q[1], q[2], q[3], s2);
}

/* Circumcentre and squared radius in floating point (for the margin test,
 * which has slack); returns 0 for a (numerically) flat tet. */
static int circumball(const double *a, const double *b, const double *c,
                      const double *d, double ctr[3], double *r2)
{
    double u[3], v[3], w[3];
    for (int j = 0; j < 3; j++) {
        u[j] = b[j] - a[j];
        v[j] = c[j] - a[j];
        w[j] = d[j] - a[j];
    }
    double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    double vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    double vw[3] = {v[1] * w[2] - v[2] * w[1], v[2] * w[0] - v[0] * w[2],
                    v[0] * w[1] - v[1] * w[0]};
    double wu[3] = {w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2],
                    w[0] * u[1] - w[1] * u[0]};
    double uv[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0]};
    double det = 2 * (u[0] * vw[0] + u[1] * vw[1] + u[2] * vw[2]);
    if (det == 0)
        return 0;
    double x[3];
    for (int j = 0; j < 3; j++)
        x[j] = (uu * vw[j] + vv * wu[j] + ww * uv[j]) / det;
    for (int j = 0; j < 3; j++)
        ctr[j] = a[j] + x[j];
    *r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    return 1;
}

int dl_space_circumball(const dl_space *s, const int32_t v[4], double ctr[3],
                        double *r2)
{
    int32_t u[4];
    memcpy(u, v, sizeof u);
    dl_tri_sort_tet(u);
    const double *x = dl_tri_xyz(s->tri);
    return circumball(x + 3 * (size_t)u[0], x + 3 * (size_t)u[1],
                      x + 3 * (size_t)u[2], x + 3 * (size_t)u[3], ctr, r2);
}

/* One chunk of the margin check: does a kept tet's ball leave the covered
 * region (grow), and the first kept tet too large for the torus (sparse,
 * -1 for none) with its radius. */
typedef struct margin_chunk {
    int grow;
    int32_t sparse;
    double r;
} margin_chunk;

typedef struct margin_scan {
    const dl_space *s;
    margin_chunk *chunk;
} margin_scan;

static void margin_task(void *arg, int32_t k)
{
    const margin_scan *m = arg;
    const dl_space *s = m->s;
    const int32_t *tv = dl_tri_tets(s->tri);
    const double *x = dl_tri_xyz(s->tri);
    double minbox = fmin(s->box[0], fmin(s->box[1], s->box[2]));
    int32_t hi = dl_chunk_end(dl_tri_nslots(s->tri), k);
    margin_chunk *out = &m->chunk[k];
    *out = (margin_chunk){0, -1, 0};
    for (int32_t t = k * DL_CHUNK; t < hi; t++) {
        if (!dl_space_kept(s, t))
            continue;
        const int32_t *v = tv + 4 * (size_t)t;
        double c[3], r2;
        if (!circumball(x + 3 * v[0], x + 3 * v[1], x + 3 * v[2],
                        x + 3 * v[3], c, &r2)) {
            out->grow = 1;
            continue;
        }
        double r = sqrt(r2) * (1 + 1e-9) + 1e-12 * minbox;
        if (r >= minbox / 4) {
            out->sparse = t;
            out->r = r;
            return;
        }
        for (int j = 0; j < 3; j++)
            if (c[j] - r < -s->margin || c[j] + r > s->box[j] + s->margin)
                out->grow = 1;
    }
}

/* 0: trusted; 1: margin too small (grow it); DL_EGEOM: too sparse (the
 * first such tet in slot order names the radius, as a serial scan would,
 * whatever the thread count). */
static int check_margin(const dl_space *s, dl_err *err)
{
    int32_t n = dl_chunks(dl_tri_nslots(s->tri));
    margin_scan m = {s, malloc((size_t)(n > 0 ? n : 1) * sizeof *m.chunk)};
    if (m.chunk == NULL)
        return oom(err);
    dl_parallel_for(s->threads, n, margin_task, &m);
    int grow = 0;
    for (int32_t k = 0; k < n; k++) {
        if (m.chunk[k].sparse >= 0) {
            double r = m.chunk[k].r;
            free(m.chunk);
            return dl_err_set(err, DL_EGEOM, "periodic set too sparse: a "
                              "Delaunay tetrahedron has circumradius %.3g, "
                              "at least 1/4 of the box (%.3g); add points",
                              r, fmin(s->box[0], fmin(s->box[1], s->box[2])));
        }
        grow |= m.chunk[k].grow;
    }
    free(m.chunk);
    return grow;
}

int dl_space_hull_facet(const dl_space *s, int32_t t, int32_t f[3],
                        int32_t *behind)
{
    const int32_t *v = dl_tri_tets(s->tri) + 4 * (size_t)t;
    if (v[0] == DL_DEAD)
        return 0;
    for (int k = 0; k < 4; k++)
        if (v[k] == DL_VINF) {
            for (int j = 0, m = 0; j < 4; j++)
                if (j != k)
                    f[m++] = v[j];
            *behind = dl_tri_nbrs(s->tri)[4 * (size_t)t + k] >> 2;
            return 1;
        }
    return 0;
}

int dl_space_hull_axes(const dl_space *s, uint8_t *fix, int32_t *npinned)
{
    uint8_t *tilted = calloc((size_t)s->n + 1, 1); /* on a tilted facet */
    if (tilted == NULL)
        return DL_ENOMEM;
    memset(fix, 0, (size_t)s->n);
    const double *x = dl_tri_xyz(s->tri);
    for (int32_t t = 0; t < dl_tri_nslots(s->tri); t++) {
        int32_t f[3], behind;
        if (!dl_space_hull_facet(s, t, f, &behind))
            continue;
        unsigned mask = 0;
        for (int a = 0; a < 3; a++)
            if (x[3 * (size_t)f[0] + a] == x[3 * (size_t)f[1] + a] &&
                x[3 * (size_t)f[0] + a] == x[3 * (size_t)f[2] + a])
                mask |= 1u << a;
        for (int k = 0; k < 3; k++) {
            fix[f[k]] |= (uint8_t)mask;
            tilted[f[k]] |= mask == 0;
        }
    }
    int32_t n = 0;
    for (int32_t i = 0; i < s->n; i++) {
        if (tilted[i])
            fix[i] = 0;
        n += fix[i] != 0;
    }
    free(tilted);
    *npinned = n;
    return DL_OK;
}

int dl_space_verify(const dl_space *s, dl_err *err)
{
    if (!s->periodic)
        return DL_OK;
    int rc = check_margin(s, err);
    if (rc == 1)
        return dl_err_set(err, DL_EGEOM, "periodic margin too small after "
                          "moving points");
    return rc;
}

static int build_once(dl_space *s, const double *xyz, dl_err *err)
{
    double *p = NULL;
    if (make_copies(s, xyz, &p) != DL_OK || index_copies(s) != DL_OK) {
        free(p);
        return oom(err);
    }
    if (s->tri == NULL && (s->tri = dl_tri_new(err)) == NULL) {
        free(p);
        return DL_ENOMEM;
    }
    int rc = dl_tri_build(s->tri, p, s->nv, s->seed, s->threads, err);
    free(p);
    return rc;
}

/* dl_space_build into triangulation tri (NULL: a new one), whose arrays
 * are reused. */
static int build_space(dl_space *s, const double *xyz, int32_t n,
                       int periodic, const double box[3], uint64_t seed,
                       int threads, dl_tri *tri, dl_err *err)
{
    memset(s, 0, sizeof *s);
    s->tri = tri;
    s->periodic = periodic;
    s->n = n;
    s->seed = seed;
    s->threads = threads;
    for (int j = 0; j < 3; j++)
        s->box[j] = periodic ? box[j] : 1.0;
    double minbox = fmin(s->box[0], fmin(s->box[1], s->box[2]));
    s->margin = periodic ? fmin(3.0 * spacing(s), minbox / 2) : 0;
    for (;;) {
        int rc = build_once(s, xyz, err);
        if (rc != DL_OK || !periodic)
            return rc;
        rc = check_margin(s, err);
        if (rc <= 0)
            return rc;
        if (s->margin >= minbox / 2)
            return dl_err_set(err, DL_EGEOM, "periodic set too sparse for "
                              "a triangulation of the torus");
        dl_tri *keep = s->tri;
        s->tri = NULL;
        double m = fmin(s->margin * 1.5, minbox / 2);
        dl_space_free(s);
        s->tri = keep;
        s->periodic = periodic;
        s->n = n;
        s->seed = seed;
        s->threads = threads;
        for (int j = 0; j < 3; j++)
            s->box[j] = box[j];
        s->margin = m;
    }
}

int dl_space_build(dl_space *s, const double *xyz, int32_t n, int periodic,
                   const double box[3], uint64_t seed, int threads,
                   dl_err *err)
{
    return build_space(s, xyz, n, periodic, box, seed, threads, NULL, err);
}

int dl_space_rebuild(dl_space *s, const double *xyz, uint64_t seed,
                     dl_err *err)
{
    dl_space was = *s;
    s->tri = NULL;
    dl_space_free(s);
    int rc = build_space(s, xyz, was.n, was.periodic, was.box, seed,
                         was.threads, was.tri, err);
    dl_space_settle(s);
    s->label = was.label;
    return rc;
}

void dl_space_settle(dl_space *s)
{
    if (s->tri != NULL)
        dl_tri_drop_spare(s->tri);
}

int dl_space_copy(const dl_space *s, dl_space *out, dl_err *err)
{
    *out = *s;
    out->tri = dl_tri_clone(s->tri, s->threads, err);
    return out->tri != NULL ? DL_OK : DL_ENOMEM;
}

void dl_space_free_copy(dl_space *s)
{
    dl_tri_free(s->tri);
    memset(s, 0, sizeof *s);
}

int dl_space_remove(dl_space *s, int32_t i, int32_t hints[DL_MAX_COPIES],
                    dl_err *err)
{
    int rc = dl_tri_remove(s->tri, i, &hints[0], err);
    for (int32_t k = s->cstart[i]; rc == DL_OK && k < s->cstart[i + 1]; k++)
        rc = dl_tri_remove(s->tri, s->clist[k], &hints[1 + k - s->cstart[i]],
                           err);
    return rc;
}

_Static_assert(DL_MAX_COPIES <= DL_PROBE_MAX, "a probe takes every copy");

/* Where copy v of a point at p goes: p plus v's offset. */
static void copy_at(const dl_space *s, int32_t v, const double p[3],
                    double c[3])
{
    for (int j = 0; j < 3; j++)
        c[j] = p[j] + s->off[3 * (size_t)v + j] * s->box[j];
}

int dl_space_insert(dl_space *s, int32_t i, const double p[3],
                    const int32_t hints[DL_MAX_COPIES], dl_err *err)
{
    int rc = dl_tri_insert(s->tri, i, p, hints[0], err);
    for (int32_t k = s->cstart[i]; rc == DL_OK && k < s->cstart[i + 1];
         k++) {
        int32_t v = s->clist[k];
        double c[3];
        copy_at(s, v, p, c);
        rc = dl_tri_insert(s->tri, v, c, hints[1 + k - s->cstart[i]], err);
    }
    return rc;
}

int dl_space_probe(dl_space *s, int32_t i, const double p[3],
                   const int32_t hints[DL_MAX_COPIES],
                   int32_t ids[DL_MAX_COPIES], double at[3 * DL_MAX_COPIES])
{
    int m = 1 + s->cstart[i + 1] - s->cstart[i];
    ids[0] = i;
    memcpy(at, p, 3 * sizeof *p);
    for (int k = 1; k < m; k++) {
        ids[k] = s->clist[s->cstart[i] + k - 1];
        copy_at(s, ids[k], p, at + 3 * k);
    }
    int rc = dl_tri_probe(s->tri, m, at, hints);
    return rc == 1 ? m : rc;
}

int dl_space_move(dl_space *s, int32_t i, const double p[3], dl_err *err)
{
    int32_t hints[DL_MAX_COPIES];
    int rc = dl_space_remove(s, i, hints, err);
    return rc == DL_OK ? dl_space_insert(s, i, p, hints, err) : rc;
}

/* The vertices of points pts[0..npts) (each point, then its copies) into
 * ids; returns their count. */
static int vertices_of(const dl_space *s, int npts, const int32_t *pts,
                       int32_t *ids)
{
    int n = 0;
    for (int k = 0; k < npts; k++) {
        ids[n++] = pts[k];
        for (int32_t c = s->cstart[pts[k]]; c < s->cstart[pts[k] + 1]; c++)
            ids[n++] = s->clist[c];
    }
    return n;
}

int dl_space_replay(dl_space *s, int npts, const int32_t *pts,
                    const double *xyz, int32_t nk, const int32_t *kill,
                    int32_t nc, const int32_t *make, int32_t *out)
{
    int32_t ids[DL_REPLAY_POINTS * DL_MAX_COPIES];
    double was[3 * DL_REPLAY_POINTS * DL_MAX_COPIES];
    if (npts < 1 || npts > DL_REPLAY_POINTS)
        return DL_EINTERNAL;
    int n = vertices_of(s, npts, pts, ids), rc = DL_OK;
    const double *at = dl_tri_xyz(s->tri);
    for (int k = 0, m = 0; k < n && rc == DL_OK; k++) {
        double p[3];
        m += ids[k] < s->n; /* the m-th point, or one of its copies */
        if (ids[k] < s->n)
            memcpy(p, xyz + 3 * (m - 1), sizeof p);
        else
            copy_at(s, ids[k], xyz + 3 * (m - 1), p);
        memcpy(was + 3 * k, at + 3 * (size_t)ids[k], sizeof p);
        rc = dl_tri_place(s->tri, ids[k], p);
    }
    if (rc == DL_OK)
        rc = dl_tri_replace(s->tri, nk, kill, nc, make, n, ids, out);
    if (rc == DL_EGEOM || rc == DL_EINTERNAL) /* refused: as it was */
        for (int k = 0; k < n; k++)
            dl_tri_place(s->tri, ids[k], was + 3 * k);
    return rc;
}

/* Half k of the slots of an export: counts the tets that go out, or with
 * fill writes them from from[k] on. The first half's come first, in slot
 * order, as one scan would write them. */
typedef struct export_job {
    const dl_space *s;
    const uint8_t *skip;
    dl_mesh *out;
    int32_t count[2], from[2];
    int fill;
} export_job;

static void export_half(void *arg, int32_t h)
{
    export_job *j = arg;
    const dl_space *s = j->s;
    const int32_t *tv = dl_tri_tets(s->tri);
    int32_t lo, hi, k = j->from[h], n = 0;
    dl_half(dl_tri_nslots(s->tri), h, &lo, &hi);
    for (int32_t t = lo; t < hi; t++) {
        if ((j->skip != NULL && j->skip[t]) || !dl_space_canonical(s, t))
            continue;
        n++;
        if (!j->fill)
            continue;
        for (int i = 0; i < 4; i++) {
            int32_t v = tv[4 * (size_t)t + i];
            j->out->tet[4 * (size_t)k + i] = label_of(s, s->orig[v]);
            for (int a = 0; s->periodic && a < 3; a++)
                j->out->offset[12 * (size_t)k + 3 * i + a] =
                    s->off[3 * v + a];
        }
        k++;
    }
    j->count[h] = n;
}

int dl_space_export(const dl_space *s, const uint8_t *skip, dl_mesh *out,
                    dl_err *err)
{
    memset(out, 0, sizeof *out);
    export_job j = {s, skip, out, {0, 0}, {0, 0}, 0};
    dl_parallel_halves(s->threads, export_half, &j);
    int32_t nt = j.count[0] + j.count[1];
    out->np = s->n;
    out->nt = nt;
    out->periodic = s->periodic;
    memcpy(out->box, s->box, sizeof out->box);
    out->xyz = dl_big_realloc(NULL, (size_t)s->n * 3 * sizeof *out->xyz);
    out->tet = dl_big_realloc(NULL, (size_t)(nt > 0 ? nt : 1) * 4 *
                                         sizeof *out->tet);
    if (s->periodic)
        out->offset = dl_big_realloc(NULL, (size_t)(nt > 0 ? nt : 1) * 12);
    if (!out->xyz || !out->tet || (s->periodic && !out->offset)) {
        dl_mesh_free(out);
        return oom(err);
    }
    const double *x = dl_tri_xyz(s->tri);
    for (int32_t i = 0; i < s->n; i++)
        memcpy(out->xyz + 3 * (size_t)label_of(s, i), x + 3 * (size_t)i,
               3 * sizeof(double));
    j.from[1] = j.count[0];
    j.fill = 1;
    dl_parallel_halves(s->threads, export_half, &j);
    return DL_OK;
}
