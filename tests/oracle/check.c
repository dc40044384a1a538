/* check.c: structural and volume checkers (see check.h). Faces are matched
 * by sorting canonical keys, so everything is O(nt log nt) and needs no
 * adjacency from the mesh under test. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check_internal.h"
#include "exact.h"

void chk_note_(char *msg, long *count, const char *fmt, ...)
{
    if (msg != NULL && *count == 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, CHK_MSG, fmt, ap);
        va_end(ap);
    }
    (*count)++;
}

/* Outward faces of a positively oriented tet: face f is opposite vertex f
 * and its normal (by the right-hand rule) points away from that vertex. */
static const int OUT_FACE[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3},
                                   {0, 2, 1}};

static int off_of(const dl_mesh *m, int32_t t, int k, int j)
{
    return m->periodic && m->offset != NULL ? m->offset[12 * t + 3 * k + j]
                                            : 0;
}

void chk_vertex(const dl_mesh *m, int32_t t, int k, double p[3])
{
    int32_t v = m->tet[4 * t + k];
    for (int j = 0; j < 3; j++) {
        p[j] = m->xyz[3 * v + j];
        if (m->periodic && m->offset != NULL)
            p[j] += (double)m->offset[12 * t + 3 * k + j] * m->box[j];
    }
}

long chk_orientation(const dl_mesh *m, char *msg)
{
    long bad = 0;
    for (int32_t t = 0; t < m->nt; t++) {
        const int32_t *v = m->tet + 4 * t;
        int ok = 1;
        for (int k = 0; k < 4 && ok; k++) {
            if (v[k] < 0 || v[k] >= m->np) {
                chk_note_(msg, &bad, "tet %d: vertex %d = %d out of range "
                          "(np = %d)", (int)t, k, (int)v[k], (int)m->np);
                ok = 0;
            }
            for (int l = 0; l < k && ok; l++)
                if (v[l] == v[k]) {
                    chk_note_(msg, &bad, "tet %d: vertex %d repeated",
                              (int)t, (int)v[k]);
                    ok = 0;
                }
            for (int j = 0; j < 3 && ok; j++)
                if (off_of(m, t, k, j) < -1 || off_of(m, t, k, j) > 1) {
                    chk_note_(msg, &bad, "tet %d: offset[%d][%d] = %d not "
                              "in -1..1", (int)t, k, j, off_of(m, t, k, j));
                    ok = 0;
                }
        }
        if (!ok)
            continue;
        double p[4][3];
        for (int k = 0; k < 4; k++)
            chk_vertex(m, t, k, p[k]);
        int s = ox_orient3d(p[0], p[1], p[2], p[3]);
        if (s <= 0)
            chk_note_(msg, &bad, "tet %d (%d %d %d %d): orientation %d",
                      (int)t, (int)v[0], (int)v[1], (int)v[2], (int)v[3], s);
    }
    return bad;
}

/* A face or tet corner: point index plus its translation. */
typedef struct corner {
    int32_t v;
    int8_t o[3];
} corner;

static int corner_cmp(const corner *a, const corner *b)
{
    if (a->v != b->v)
        return a->v < b->v ? -1 : 1;
    for (int j = 0; j < 3; j++)
        if (a->o[j] != b->o[j])
            return a->o[j] < b->o[j] ? -1 : 1;
    return 0;
}

/* Insertion sort of n corners; returns the parity of the permutation (0
 * even), or -1 when two corners are equal (a degenerate simplex). Then
 * expresses every offset relative to the first corner, so that copies of
 * one simplex under translation get the same key. */
static int canon(corner *c, int n)
{
    int parity = 0;
    for (int i = 1; i < n; i++)
        for (int k = i; k > 0 && corner_cmp(&c[k - 1], &c[k]) > 0; k--) {
            corner t = c[k];
            c[k] = c[k - 1];
            c[k - 1] = t;
            parity ^= 1;
        }
    for (int i = 1; i < n; i++)
        if (corner_cmp(&c[i - 1], &c[i]) == 0)
            return -1;
    for (int i = n - 1; i >= 0; i--)
        for (int j = 0; j < 3; j++)
            c[i].o[j] = (int8_t)(c[i].o[j] - c[0].o[j]);
    return parity;
}

typedef struct face_rec {
    corner c[3];   /* canonical key */
    int32_t tet;
    int8_t local;  /* face index in the tet */
    int8_t parity; /* of the outward triple against the key order */
} face_rec;

static int face_cmp(const void *pa, const void *pb)
{
    const face_rec *a = pa, *b = pb;
    for (int i = 0; i < 3; i++) {
        int r = corner_cmp(&a->c[i], &b->c[i]);
        if (r != 0)
            return r;
    }
    return a->tet != b->tet ? (a->tet < b->tet ? -1 : 1)
                            : a->local - b->local;
}

static void get_corner(const dl_mesh *m, int32_t t, int k, corner *c)
{
    c->v = m->tet[4 * t + k];
    for (int j = 0; j < 3; j++)
        c->o[j] = (int8_t)off_of(m, t, k, j);
}

/* All 4 nt faces, sorted by key; NULL when out of memory. Degenerate
 * faces (repeated corners) are counted in *bad. */
static face_rec *sorted_faces(const dl_mesh *m, long *bad, char *msg)
{
    face_rec *f = malloc((size_t)m->nt * 4 * sizeof *f + 1);
    if (f == NULL)
        return NULL;
    for (int32_t t = 0; t < m->nt; t++)
        for (int i = 0; i < 4; i++) {
            face_rec *r = &f[4 * t + i];
            for (int k = 0; k < 3; k++)
                get_corner(m, t, OUT_FACE[i][k], &r->c[k]);
            r->tet = t;
            r->local = (int8_t)i;
            int p = canon(r->c, 3);
            if (p < 0)
                chk_note_(msg, bad, "tet %d face %d: repeated corner",
                          (int)t, i);
            r->parity = (int8_t)(p < 0 ? 0 : p);
        }
    qsort(f, (size_t)m->nt * 4, sizeof *f, face_cmp);
    return f;
}

static int same_key(const face_rec *a, const face_rec *b)
{
    for (int i = 0; i < 3; i++)
        if (corner_cmp(&a->c[i], &b->c[i]) != 0)
            return 0;
    return 1;
}

/* Hull edge of a boundary face: undirected key (lo, hi), its direction in
 * the face's outward triple, the face and the face's third vertex. */
typedef struct hull_edge {
    int32_t lo, hi;
    int32_t face;  /* index into the hull face list */
    int32_t apex;  /* the face's vertex off this edge */
    int8_t fwd;    /* 1 when the face runs lo -> hi */
} hull_edge;

static int edge_cmp(const void *pa, const void *pb)
{
    const hull_edge *a = pa, *b = pb;
    if (a->lo != b->lo)
        return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi)
        return a->hi < b->hi ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

static int32_t uf_find(int32_t *up, int32_t x)
{
    while (up[x] != x) {
        up[x] = up[up[x]];
        x = up[x];
    }
    return x;
}

/* Outward vertex triple of hull face (tet, local). */
static void hull_triple(const dl_mesh *m, int32_t tet, int local,
                        int32_t v[3])
{
    for (int k = 0; k < 3; k++)
        v[k] = m->tet[4 * tet + OUT_FACE[local][k]];
}

/* Checks that the hull faces hf[nh] (tet * 4 + local) form one closed,
 * consistently oriented, locally convex surface. */
static long check_hull_surface(const dl_mesh *m, const int32_t *hf,
                               int32_t nh, hull_edge *e, int32_t *up,
                               char *msg)
{
    long bad = 0;
    for (int32_t f = 0; f < nh; f++) {
        int32_t v[3];
        hull_triple(m, hf[f] / 4, hf[f] % 4, v);
        up[f] = f;
        for (int k = 0; k < 3; k++) {
            hull_edge *r = &e[3 * f + k];
            int32_t a = v[k], b = v[(k + 1) % 3];
            r->lo = a < b ? a : b;
            r->hi = a < b ? b : a;
            r->fwd = (int8_t)(a < b);
            r->face = f;
            r->apex = v[(k + 2) % 3];
        }
    }
    qsort(e, (size_t)nh * 3, sizeof *e, edge_cmp);
    for (int64_t i = 0; i < (int64_t)nh * 3;) {
        int64_t j = i;
        while (j < (int64_t)nh * 3 && e[j].lo == e[i].lo && e[j].hi == e[i].hi)
            j++;
        if (j - i != 2 || e[i].fwd == e[i + 1].fwd) {
            chk_note_(msg, &bad, "hull edge (%d %d): in %d hull faces%s",
                      (int)e[i].lo, (int)e[i].hi, (int)(j - i),
                      j - i == 2 ? " with the same direction" : "");
        } else {
            for (int s = 0; s < 2; s++) {
                int32_t v[3];
                const hull_edge *me = &e[i + s], *other = &e[i + 1 - s];
                hull_triple(m, hf[me->face] / 4, hf[me->face] % 4, v);
                if (ox_orient3d(m->xyz + 3 * v[0], m->xyz + 3 * v[1],
                                m->xyz + 3 * v[2],
                                m->xyz + 3 * other->apex) > 0)
                    chk_note_(msg, &bad, "hull edge (%d %d): not convex, "
                              "point %d outside hull face (%d %d %d)",
                              (int)me->lo, (int)me->hi, (int)other->apex,
                              (int)v[0], (int)v[1], (int)v[2]);
            }
            up[uf_find(up, e[i].face)] = uf_find(up, e[i + 1].face);
        }
        i = j;
    }
    int32_t roots = 0;
    for (int32_t f = 0; f < nh; f++)
        roots += uf_find(up, f) == f;
    if (roots != 1)
        chk_note_(msg, &bad, "hull surface has %d components", (int)roots);
    return bad;
}

/* Hull: closed convex surface and every point used by some tet. */
static long check_hull(const dl_mesh *m, const int32_t *hf, int32_t nh,
                       char *msg)
{
    long bad = 0;
    hull_edge *e = malloc((size_t)nh * 3 * sizeof *e + 1);
    int32_t *up = malloc((size_t)nh * sizeof *up + 1);
    char *used = calloc((size_t)m->np + 1, 1);
    if (e == NULL || up == NULL || used == NULL) {
        bad = -1;
        goto done;
    }
    if (nh == 0)
        chk_note_(msg, &bad, "no hull faces");
    else
        bad += check_hull_surface(m, hf, nh, e, up, msg);
    for (int64_t i = 0; i < 4 * (int64_t)m->nt; i++)
        used[m->tet[i]] = 1;
    for (int32_t p = 0; p < m->np; p++)
        if (!used[p])
            chk_note_(msg, &bad, "point %d is in no tet", (int)p);
done:
    free(e);
    free(up);
    free(used);
    return bad;
}

/* Groups the sorted faces: pairs must have opposite parity; single faces
 * are hull faces (bounded, collected into *hf) or errors (periodic). */
static long match_faces(const dl_mesh *m, const face_rec *f, int32_t *hf,
                        int32_t *nh, char *msg)
{
    long bad = 0;
    int64_t n = 4 * (int64_t)m->nt;
    *nh = 0;
    for (int64_t i = 0; i < n;) {
        int64_t j = i + 1;
        while (j < n && same_key(&f[i], &f[j]))
            j++;
        const corner *c = f[i].c;
        if (j - i == 1 && !m->periodic) {
            hf[(*nh)++] = 4 * f[i].tet + f[i].local;
        } else if (j - i != 2) {
            chk_note_(msg, &bad, "face (%d %d %d) of tet %d: in %d tets",
                      (int)c[0].v, (int)c[1].v, (int)c[2].v, (int)f[i].tet,
                      (int)(j - i));
        } else if (f[i].parity == f[i + 1].parity) {
            chk_note_(msg, &bad, "face (%d %d %d): tets %d and %d lie on "
                      "the same side", (int)c[0].v, (int)c[1].v,
                      (int)c[2].v, (int)f[i].tet, (int)f[i + 1].tet);
        }
        i = j;
    }
    return bad;
}

typedef struct tet_key {
    corner c[4];
    int32_t tet;
} tet_key;

static int tet_key_cmp(const void *pa, const void *pb)
{
    const tet_key *a = pa, *b = pb;
    for (int i = 0; i < 4; i++) {
        int r = corner_cmp(&a->c[i], &b->c[i]);
        if (r != 0)
            return r;
    }
    return a->tet < b->tet ? -1 : a->tet > b->tet;
}

static int same_tet(const tet_key *a, const tet_key *b)
{
    for (int i = 0; i < 4; i++)
        if (corner_cmp(&a->c[i], &b->c[i]) != 0)
            return 0;
    return 1;
}

/* Keys of tets[4n] with offs[12n] (NULL: all 0), sorted; NULL on OOM. */
static tet_key *sorted_tets(const int32_t *tets, const int8_t *offs,
                            int32_t n)
{
    tet_key *k = malloc((size_t)n * sizeof *k + 1);
    if (k == NULL)
        return NULL;
    for (int32_t t = 0; t < n; t++) {
        for (int i = 0; i < 4; i++) {
            k[t].c[i].v = tets[4 * t + i];
            for (int j = 0; j < 3; j++)
                k[t].c[i].o[j] = offs != NULL ? offs[12 * t + 3 * i + j] : 0;
        }
        k[t].tet = t;
        canon(k[t].c, 4);
    }
    qsort(k, (size_t)n, sizeof *k, tet_key_cmp);
    return k;
}

/* Periodic: canonical copy of each tet, and no tet twice. */
static long check_periodic_tets(const dl_mesh *m, char *msg)
{
    long bad = 0;
    for (int32_t t = 0; t < m->nt; t++) {
        int kmin = 0;
        for (int k = 1; k < 4; k++)
            if (m->tet[4 * t + k] < m->tet[4 * t + kmin])
                kmin = k;
        for (int j = 0; j < 3; j++)
            if (off_of(m, t, kmin, j) != 0) {
                chk_note_(msg, &bad, "tet %d: vertex %d (smallest index) "
                          "has offset[%d] = %d, not the canonical copy",
                          (int)t, (int)m->tet[4 * t + kmin], j,
                          off_of(m, t, kmin, j));
                break;
            }
    }
    tet_key *k = sorted_tets(m->tet, m->offset, m->nt);
    if (k == NULL)
        return -1;
    for (int32_t i = 1; i < m->nt; i++)
        if (same_tet(&k[i - 1], &k[i]))
            chk_note_(msg, &bad, "tets %d and %d are the same periodic tet",
                      (int)k[i - 1].tet, (int)k[i].tet);
    free(k);
    return bad;
}

long chk_faces(const dl_mesh *m, int flags, char *msg)
{
    long bad = 0;
    int32_t nh = 0;
    if (m->nt <= 0) {
        chk_note_(msg, &bad, "no tets");
        return bad;
    }
    face_rec *f = sorted_faces(m, &bad, msg);
    int32_t *hf = malloc((size_t)m->nt * 4 * sizeof *hf);
    if (f == NULL || hf == NULL) {
        free(f);
        free(hf);
        return -1;
    }
    bad += match_faces(m, f, hf, &nh, bad ? NULL : msg);
    free(f);
    if (m->periodic) {
        long r = check_periodic_tets(m, bad ? NULL : msg);
        bad = r < 0 ? -1 : bad + r;
    } else if (flags & CHK_HULL) {
        long r = check_hull(m, hf, nh, bad ? NULL : msg);
        bad = r < 0 ? -1 : bad + r;
    }
    free(hf);
    return bad;
}

int chk_face_neighbours(const dl_mesh *m, int32_t *nbr)
{
    long bad = 0;
    face_rec *f = sorted_faces(m, &bad, NULL);
    if (f == NULL)
        return -1;
    for (int32_t k = 0; k < 4 * m->nt; k++)
        nbr[k] = -1;
    for (int32_t i = 0, j; i < 4 * m->nt; i = j) {
        for (j = i + 1; j < 4 * m->nt && same_key(&f[i], &f[j]); j++)
            ;
        if (j - i == 2) {
            nbr[4 * f[i].tet + f[i].local] = f[j - 1].tet;
            nbr[4 * f[j - 1].tet + f[j - 1].local] =
                f[i].tet;
        }
    }
    free(f);
    return 0;
}

/* 6 * signed volume of pqrs, in long double. */
static long double vol6(const double *p, const double *q, const double *r,
                        const double *s)
{
    long double u[3], v[3], w[3];
    for (int j = 0; j < 3; j++) {
        u[j] = (long double)q[j] - p[j];
        v[j] = (long double)r[j] - p[j];
        w[j] = (long double)s[j] - p[j];
    }
    return u[0] * (v[1] * w[2] - v[2] * w[1])
         + u[1] * (v[2] * w[0] - v[0] * w[2])
         + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/* Volume enclosed by the faces seen once, by the divergence theorem:
 * sum over outward boundary triangles abc of det[a-o; b-o; c-o] / 6, with o
 * the centroid of the points (any o works; the centroid keeps terms
 * small). */
static long boundary_volume(const dl_mesh *m, long double *vol, char *msg)
{
    long bad = 0;
    long double o[3] = {0.0L, 0.0L, 0.0L}, acc = 0.0L;
    double od[3];
    face_rec *f = sorted_faces(m, &bad, msg);
    if (f == NULL)
        return -1;
    for (int32_t p = 0; p < m->np; p++)
        for (int j = 0; j < 3; j++)
            o[j] += m->xyz[3 * p + j];
    for (int j = 0; j < 3; j++)
        od[j] = (double)(o[j] / (m->np > 0 ? m->np : 1));
    int64_t n = 4 * (int64_t)m->nt;
    for (int64_t i = 0; i < n;) {
        int64_t j = i + 1;
        while (j < n && same_key(&f[i], &f[j]))
            j++;
        if (j - i == 1) {
            int32_t v[3];
            hull_triple(m, f[i].tet, f[i].local, v);
            acc += vol6(od, m->xyz + 3 * v[0], m->xyz + 3 * v[1],
                        m->xyz + 3 * v[2]);
        }
        i = j;
    }
    free(f);
    *vol = acc / 6.0L;
    return bad;
}

long chk_volume(const dl_mesh *m, double *sum, double *ref, char *msg)
{
    long bad = 0;
    long double total = 0.0L, want;
    for (int32_t t = 0; t < m->nt; t++) {
        double p[4][3];
        for (int k = 0; k < 4; k++)
            chk_vertex(m, t, k, p[k]);
        long double v = vol6(p[0], p[1], p[2], p[3]) / 6.0L;
        if (!(v > 0.0L))
            chk_note_(msg, &bad, "tet %d: volume %.17g", (int)t, (double)v);
        total += v;
    }
    if (m->periodic) {
        want = (long double)m->box[0] * m->box[1] * m->box[2];
    } else {
        long r = boundary_volume(m, &want, bad ? NULL : msg);
        if (r < 0)
            return -1;
        bad += r;
    }
    if (sum != NULL)
        *sum = (double)total;
    if (ref != NULL)
        *ref = (double)want;
    if (!(fabsl(total - want) <= 1e-9L * fabsl(want)))
        chk_note_(msg, &bad, "tet volumes sum to %.17g, expected %.17g "
                  "(%s)", (double)total, (double)want,
                  m->periodic ? "cell volume" : "boundary volume");
    return bad;
}

long chk_compare_tets(const int32_t *ta, const int8_t *oa, int32_t na,
                      const int32_t *tb, const int8_t *ob, int32_t nb,
                      long *only_a, long *only_b, char *msg)
{
    long na_only = 0, nb_only = 0, cnt = 0;
    tet_key *ka = sorted_tets(ta, oa, na), *kb = sorted_tets(tb, ob, nb);
    if (ka == NULL || kb == NULL) {
        free(ka);
        free(kb);
        return -1;
    }
    int32_t i = 0, j = 0;
    while (i < na || j < nb) {
        int r = i >= na ? 1 : j >= nb ? -1 : 0;
        if (r == 0)
            for (int c = 0; c < 4 && r == 0; c++)
                r = corner_cmp(&ka[i].c[c], &kb[j].c[c]);
        if (r == 0) {
            i++;
            j++;
            continue;
        }
        const tet_key *k = r < 0 ? &ka[i] : &kb[j];
        chk_note_(msg, &cnt, "tet (%d %d %d %d) only in %s (its index %d)",
                  (int)k->c[0].v, (int)k->c[1].v, (int)k->c[2].v,
                  (int)k->c[3].v, r < 0 ? "A" : "B", (int)k->tet);
        if (r < 0) {
            na_only++;
            i++;
        } else {
            nb_only++;
            j++;
        }
    }
    free(ka);
    free(kb);
    if (only_a != NULL)
        *only_a = na_only;
    if (only_b != NULL)
        *only_b = nb_only;
    return na_only + nb_only;
}

double chk_tet_min_dihedral(const double *a, const double *b, const double *c,
                            const double *d)
{
    const double *p[4] = {a, b, c, d};
    long double n[4][3], best = 180.0L;
    for (int f = 0; f < 4; f++) {
        long double u[3], v[3];
        const double *o = p[OUT_FACE[f][0]];
        for (int j = 0; j < 3; j++) {
            u[j] = (long double)p[OUT_FACE[f][1]][j] - o[j];
            v[j] = (long double)p[OUT_FACE[f][2]][j] - o[j];
        }
        n[f][0] = u[1] * v[2] - u[2] * v[1];
        n[f][1] = u[2] * v[0] - u[0] * v[2];
        n[f][2] = u[0] * v[1] - u[1] * v[0];
    }
    /* The interior angle between faces f and g is pi minus the angle of
     * their outward normals; atan2 keeps it accurate near 0 and 180. */
    for (int f = 0; f < 4; f++)
        for (int g = f + 1; g < 4; g++) {
            long double x[3], dot = 0.0L;
            x[0] = n[f][1] * n[g][2] - n[f][2] * n[g][1];
            x[1] = n[f][2] * n[g][0] - n[f][0] * n[g][2];
            x[2] = n[f][0] * n[g][1] - n[f][1] * n[g][0];
            for (int j = 0; j < 3; j++)
                dot += n[f][j] * n[g][j];
            long double ang = atan2l(sqrtl(x[0] * x[0] + x[1] * x[1]
                                           + x[2] * x[2]), -dot);
            if (ang < best)
                best = ang;
        }
    return (double)(best * 180.0L / 3.14159265358979323846264338327950288L);
}

double chk_min_dihedral(const dl_mesh *m, int32_t *worst)
{
    double best = 90.0;
    int32_t at = -1;
    for (int32_t t = 0; t < m->nt; t++) {
        double p[4][3];
        for (int k = 0; k < 4; k++)
            chk_vertex(m, t, k, p[k]);
        double a = chk_tet_min_dihedral(p[0], p[1], p[2], p[3]);
        if (a < best || at < 0) {
            best = a < best ? a : best;
            at = t;
        }
    }
    if (worst != NULL)
        *worst = at;
    return best;
}

long chk_delaunay(const dl_mesh *m, int flags, char *msg)
{
    long bad = 0, r;
    if (msg != NULL)
        msg[0] = '\0';
    r = chk_orientation(m, msg);
    if (r < 0)
        return -1;
    bad += r;
    if (bad > 0)
        return bad; /* the other checks assume valid indices */
    r = chk_faces(m, flags, msg);
    if (r < 0)
        return -1;
    bad += r;
    r = chk_volume(m, NULL, NULL, bad ? NULL : msg);
    if (r < 0)
        return -1;
    bad += r;
    r = chk_empty_sphere(m, bad ? NULL : msg);
    if (r < 0)
        return -1;
    return bad + r;
}
