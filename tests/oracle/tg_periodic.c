/* tg_periodic.c: a periodic Delaunay reference built from TetGen alone
 * (see tetgen_bridge.h). Sound because a kept tet's circumball lies inside
 * the copied region, where the copies are all of S0 + Z^3; complete
 * because the kept volumes must sum to the cell volume. */
#include <math.h>
#include <stdlib.h>

#include "exact.h"
#include "tetgen_bridge.h"

typedef struct copies {
    int32_t n;
    double *xyz;  /* 3n positions xyz + k * box */
    int32_t *src; /* n: the original point */
    int8_t *k;    /* 3n: the translation */
} copies;

static void copies_free(copies *c)
{
    free(c->xyz);
    free(c->src);
    free(c->k);
}

/* Every translate (k in -1..1 per axis) within margin m of the cell. */
static int make_copies(const double *xyz, int32_t np, const double *box,
                       const double *m, copies *c)
{
    size_t cap = (size_t)np * 27;
    c->n = 0;
    c->xyz = malloc(cap * 3 * sizeof *c->xyz);
    c->src = malloc(cap * sizeof *c->src);
    c->k = malloc(cap * 3);
    if (c->xyz == NULL || c->src == NULL || c->k == NULL)
        return -1;
    for (int32_t i = 0; i < np; i++)
        for (int t = 0; t < 27; t++) {
            int k[3] = {t % 3 - 1, t / 3 % 3 - 1, t / 9 - 1}, in = 1;
            double p[3];
            for (int j = 0; j < 3; j++) {
                p[j] = xyz[3 * i + j] + (double)k[j] * box[j];
                in = in && p[j] >= -m[j] && p[j] < box[j] + m[j];
            }
            if (!in)
                continue;
            for (int j = 0; j < 3; j++) {
                c->xyz[3 * c->n + j] = p[j];
                c->k[3 * c->n + j] = (int8_t)k[j];
            }
            c->src[c->n++] = i;
        }
    return 0;
}

/* Keeps tet q of the copies' Delaunay when it is the canonical copy; -1
 * when its circumball leaves the copied region (margin too small). */
static int keep_tet(const copies *c, const int32_t *q, const double *box,
                    const double *m, int32_t *tets, int8_t *offs,
                    int32_t *nt)
{
    int kmin = 0;
    for (int i = 1; i < 4; i++)
        if (c->src[q[i]] < c->src[q[kmin]])
            kmin = i;
    for (int j = 0; j < 3; j++)
        if (c->k[3 * q[kmin] + j] != 0)
            return 0;
    for (int i = 0; i < 4; i++)
        if (i != kmin && c->src[q[i]] == c->src[q[kmin]])
            return -1; /* two copies of one point: far too sparse */
    double ctr[3], r;
    if (ox_search_ball(c->xyz + 3 * q[0], c->xyz + 3 * q[1],
                       c->xyz + 3 * q[2], c->xyz + 3 * q[3], ctr, &r) != 0)
        return -1;
    for (int j = 0; j < 3; j++)
        if (!(ctr[j] - r >= -m[j] && ctr[j] + r <= box[j] + m[j]))
            return -1;
    for (int i = 0; i < 4; i++) {
        tets[4 * *nt + i] = c->src[q[i]];
        for (int j = 0; j < 3; j++)
            offs[12 * *nt + 3 * i + j] = c->k[3 * q[i] + j];
    }
    (*nt)++;
    return 0;
}

static long double tet_volume(const double *a, const double *b,
                              const double *c, const double *d)
{
    long double u[3], v[3], w[3];
    for (int j = 0; j < 3; j++) {
        u[j] = (long double)b[j] - a[j];
        v[j] = (long double)c[j] - a[j];
        w[j] = (long double)d[j] - a[j];
    }
    return (u[0] * (v[1] * w[2] - v[2] * w[1])
          + u[1] * (v[2] * w[0] - v[0] * w[2])
          + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0L;
}

/* One attempt with margin m: 0 done, 1 retry with a larger margin, -1
 * failure. */
static int attempt(const double *xyz, int32_t np, const double *box,
                   const double *m, int32_t **tets, int8_t **offs,
                   int32_t *nt)
{
    copies c;
    int32_t *all = NULL, nall = 0;
    long double vol = 0.0L;
    int rc = -1;
    *tets = NULL;
    *offs = NULL;
    *nt = 0;
    if (make_copies(xyz, np, box, m, &c) != 0
        || tg_delaunay(c.xyz, c.n, &all, &nall, NULL) != 0)
        goto done;
    *tets = malloc((size_t)nall * 4 * sizeof **tets);
    *offs = malloc((size_t)nall * 12);
    if (*tets == NULL || *offs == NULL)
        goto done;
    rc = 0;
    for (int32_t t = 0; t < nall && rc == 0; t++)
        if (keep_tet(&c, all + 4 * t, box, m, *tets, *offs, nt) != 0)
            rc = 1;
    for (int32_t t = 0; t < *nt && rc == 0; t++) {
        double p[4][3];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 3; j++)
                p[i][j] = xyz[3 * (*tets)[4 * t + i] + j]
                        + (double)(*offs)[12 * t + 3 * i + j] * box[j];
        vol += tet_volume(p[0], p[1], p[2], p[3]);
    }
    long double want = (long double)box[0] * box[1] * box[2];
    if (rc == 0 && !(fabsl(vol - want) <= 1e-9L * want))
        rc = 1;
done:
    if (rc != 0) {
        free(*tets);
        free(*offs);
        *tets = NULL;
        *offs = NULL;
        *nt = 0;
    }
    free(all);
    copies_free(&c);
    return rc;
}

int tg_periodic_delaunay(const double *xyz, int32_t np, const double box[3],
                         int32_t **tets, int8_t **offs, int32_t *nt)
{
    double spacing = cbrt(box[0] * box[1] * box[2] / (np > 0 ? np : 1));
    double fac = 3.0;
    *tets = NULL;
    *offs = NULL;
    *nt = 0;
    if (np < 1)
        return -1;
    for (;;) {
        double m[3];
        int full = 1;
        for (int j = 0; j < 3; j++) {
            m[j] = fmin(fac * spacing, box[j]);
            full = full && m[j] == box[j];
        }
        int rc = attempt(xyz, np, box, m, tets, offs, nt);
        if (rc <= 0)
            return rc;
        if (full)
            return -1;
        fac *= 1.6;
    }
}
