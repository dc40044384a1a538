/* validate.c: checks of a point set before any triangulation (validate.h).
 * Near-duplicates are found with a hash grid of cells of side 2 tol (tol =
 * 1e-12 of the diagonal): a close pair lies in one cell or in two
 * neighbouring ones, across faces that each point is within tol of, so a
 * point looks at 7 neighbouring cells; and a cell holding no close pair has
 * at most 64 points (512 in a periodic box, whose cells are up to 4 tol
 * wide: split it into sub-cubes of side < tol/2, whose diagonal is < tol),
 * so the work is O(n). Degeneracy is decided with the exact dl_orient3d. */
#include "validate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "predicates.h"

#define NEAR_REL 1e-12     /* near-duplicate distance, relative */
#define CELL_MAX_KEY 0x1p50 /* grid keys stay far inside int64 */

/* Finiteness, DL_COORD_MIN <= |x| <= DL_COORD_MAX for nonzero x (the
 * predicates' range, predicates.h) and, for periodic sets, the box. */
static int check_coords(const double *xyz, int32_t np, int periodic,
                        const double *box, dl_err *err)
{
    for (int64_t i = 0; i < 3 * (int64_t)np; i++) {
        double x = xyz[i];
        int p = (int)(i / 3), j = (int)(i % 3);
        if (!isfinite(x))
            return dl_err_set(err, DL_EINPUT, "points[%d][%d] = %.17g: not a "
                              "finite number", p, j, x);
        if (fabs(x) > DL_COORD_MAX)
            return dl_err_set(err, DL_EINPUT, "points[%d][%d] = %.17g: beyond "
                              "the coordinate limit %g", p, j, x,
                              DL_COORD_MAX);
        /* the exact predicates need it: smaller products can underflow */
        if (x != 0.0 && fabs(x) < DL_COORD_MIN)
            return dl_err_set(err, DL_EINPUT, "points[%d][%d] = %.17g: "
                              "nonzero but below %g in magnitude (use 0)",
                              p, j, x, DL_COORD_MIN);
        if (periodic && !(x >= 0.0 && x < box[j]))
            return dl_err_set(err, DL_EINPUT, "points[%d][%d] = %.17g: outside "
                              "the periodic box [0, %.17g)", p, j, x, box[j]);
    }
    return DL_OK;
}

/* The grid of near-duplicate cells. */
typedef struct grid {
    const double *xyz;
    int periodic;
    double lo[3];          /* bounded: corner of the bounding box */
    double div[3], mult[3];/* key = floor((x - lo) / div * mult) */
    int64_t nc[3];         /* periodic: cells per axis (keys wrap) */
    double box[3];
    double diag;           /* bounding-box (bounded) or box diagonal */
    int64_t *key;          /* 3 per point */
    int8_t *side;          /* 3 per point: -1 or +1, the nearer face */
    int32_t *next;         /* chain of the points of one cell */
    struct slot {
        int32_t pt;        /* first point of a cell, or -1 */
        uint32_t tag;      /* high half of the cell's hash */
    } *slot;               /* open-addressing hash table of the cells */
    uint64_t mask;
    uint64_t *occ;         /* bit per hash value: some cell there is filled */
    uint64_t occ_mask;     /* number of bits - 1 */
} grid;

static uint64_t mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static uint64_t key_hash(const int64_t *k)
{
    return mix64((uint64_t)k[0] ^ mix64((uint64_t)k[1]
                 ^ mix64((uint64_t)k[2] + 0x9e3779b97f4a7c15ULL)));
}

/* Occupancy bit of a hash: its high half first, as the slot index uses
 * the low bits. */
static uint64_t occ_bit(const grid *g, uint64_t hash)
{
    return (hash >> 32 | hash << 32) & g->occ_mask;
}

/* Slot of the cell with key k (hash = key_hash(k)): the one holding it, or
 * the empty one where it would go. The tags spare most reads of the keys
 * of other cells. */
static uint64_t grid_find(const grid *g, const int64_t *k, uint64_t hash)
{
    uint64_t h = hash & g->mask;
    uint32_t tag = (uint32_t)(hash >> 32);
    while (g->slot[h].pt >= 0) {
        if (g->slot[h].tag == tag) {
            const int64_t *q = g->key + 3 * (int64_t)g->slot[h].pt;
            if (q[0] == k[0] && q[1] == k[1] && q[2] == k[2])
                return h;
        }
        h = (h + 1) & g->mask;
    }
    return h;
}

/* Squared distance of points a and b over diag^2 (on the torus when
 * periodic); scaled first so that tiny or huge sets neither underflow nor
 * overflow. */
static double rel_d2(const grid *g, int32_t a, int32_t b)
{
    double s = 0.0;
    for (int j = 0; j < 3; j++) {
        double d = g->xyz[3 * (int64_t)a + j] - g->xyz[3 * (int64_t)b + j];
        if (g->periodic) {
            if (d > 0.5 * g->box[j])
                d -= g->box[j];
            else if (d < -0.5 * g->box[j])
                d += g->box[j];
        }
        d /= g->diag;
        s += d * d;
    }
    return s;
}

static int report_pair(const grid *g, int32_t a, int32_t b, dl_err *err)
{
    const double *p = g->xyz + 3 * (int64_t)a, *q = g->xyz + 3 * (int64_t)b;
    if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2])
        return dl_err_set(err, DL_EGEOM, "points[%d] and points[%d] are "
                          "duplicates (both at (%.17g, %.17g, %.17g))",
                          (int)a, (int)b, p[0], p[1], p[2]);
    return dl_err_set(err, DL_EGEOM, "points[%d] and points[%d] are closer "
                      "than %g of the %s diagonal (distance %.17g%s)",
                      (int)a, (int)b, NEAR_REL,
                      g->periodic ? "box" : "bounding-box",
                      sqrt(rel_d2(g, a, b)) * g->diag,
                      g->periodic ? " on the torus" : "");
}

/* Key scaling: cells of side 2 tol = 2 diag NEAR_REL (periodic: box / nc,
 * a whole number of cells per side, at least that large and below twice
 * that, so that keys wrap). */
static int grid_setup(grid *g, const double *xyz, int32_t np, int periodic,
                      const double *box, dl_err *err)
{
    memset(g, 0, sizeof *g);
    g->xyz = xyz;
    g->periodic = periodic;
    double hi[3], d2 = 0.0, big = 0.0;
    for (int j = 0; j < 3; j++) {
        g->lo[j] = hi[j] = periodic ? 0.0 : xyz[j];
        if (periodic)
            hi[j] = g->box[j] = box[j];
        for (int32_t i = 0; !periodic && i < np; i++) {
            double x = xyz[3 * (int64_t)i + j];
            g->lo[j] = x < g->lo[j] ? x : g->lo[j];
            hi[j] = x > hi[j] ? x : hi[j];
        }
        big = hi[j] - g->lo[j] > big ? hi[j] - g->lo[j] : big;
    }
    if (big == 0.0)
        return report_pair(g, 0, 1, err);
    for (int j = 0; j < 3; j++) {
        double e = (hi[j] - g->lo[j]) / big;
        d2 += e * e;
    }
    g->diag = big * sqrt(d2);
    for (int j = 0; j < 3; j++) {
        /* (x - lo) / div is in [0, 1], so nothing overflows even when the
         * diagonal is tiny */
        g->div[j] = periodic ? box[j] : g->diag;
        double nc = floor(g->div[j] / g->diag / (2 * NEAR_REL));
        nc = nc < 1.0 ? 1.0 : nc > CELL_MAX_KEY ? CELL_MAX_KEY : nc;
        g->mult[j] = periodic ? nc : 1.0 / (2 * NEAR_REL);
        g->nc[j] = (int64_t)nc;
    }
    return DL_OK;
}

/* Cell of point i, and per axis the face of the cell it is nearer to. */
static void point_key(const grid *g, int32_t i, int64_t *k, int8_t *side)
{
    for (int j = 0; j < 3; j++) {
        double t = (g->xyz[3 * (int64_t)i + j] - g->lo[j]) / g->div[j]
                   * g->mult[j];
        double c = floor(t);
        c = !(c >= 0.0) ? 0.0 : c > CELL_MAX_KEY ? CELL_MAX_KEY : c;
        k[j] = (int64_t)c;
        if (g->periodic && k[j] >= g->nc[j])
            k[j] = g->nc[j] - 1;
        side[j] = t - (double)k[j] < 0.5 ? -1 : 1;
    }
}

/* Inserts every point in index order, comparing it with the points already
 * in its cell (at most 64 of them unless a close pair is found). */
static int grid_fill(grid *g, int32_t np, dl_err *err)
{
    for (int32_t i = 0; i < np; i++) {
        int64_t *k = g->key + 3 * (int64_t)i;
        point_key(g, i, k, g->side + 3 * (int64_t)i);
        uint64_t hash = key_hash(k), h = grid_find(g, k, hash);
        g->next[i] = g->slot[h].pt;
        for (int32_t q = g->slot[h].pt; q >= 0; q = g->next[q])
            if (rel_d2(g, q, i) < NEAR_REL * NEAR_REL)
                return report_pair(g, q, i, err);
        g->slot[h].pt = i;
        g->slot[h].tag = (uint32_t)(hash >> 32);
        uint64_t b = occ_bit(g, hash);
        g->occ[b >> 6] |= 1ull << (b & 63);
    }
    return DL_OK;
}

/* Compares point i with the points of the 7 neighbouring cells across the
 * faces it is nearer to (a point of any other cell is more than tol away;
 * a close pair with one point far from the shared face is seen from the
 * other point's side). Nearly all of those cells are empty, and the
 * occupancy bits, 16 per point, say so without a cache miss in the table
 * (8 times larger) for most of them. */
static int grid_cross(const grid *g, int32_t i, dl_err *err)
{
    const int64_t *k = g->key + 3 * (int64_t)i;
    const int8_t *side = g->side + 3 * (int64_t)i;
    for (int o = 1; o < 8; o++) {
        int64_t nk[3];
        int skip = 0;
        for (int j = 0; j < 3; j++) {
            nk[j] = k[j] + (((o >> j) & 1) ? side[j] : 0);
            if (g->periodic)
                nk[j] = nk[j] < 0 ? nk[j] + g->nc[j]
                      : nk[j] >= g->nc[j] ? nk[j] - g->nc[j] : nk[j];
            else if (nk[j] < 0)
                skip = 1;
        }
        if (skip)
            continue;
        uint64_t hash = key_hash(nk), b = occ_bit(g, hash);
        if (!(g->occ[b >> 6] >> (b & 63) & 1))
            continue;
        uint64_t h = grid_find(g, nk, hash);
        for (int32_t q = g->slot[h].pt; q >= 0; q = g->next[q])
            if (q != i && rel_d2(g, q, i) < NEAR_REL * NEAR_REL)
                return report_pair(g, q < i ? q : i, q < i ? i : q, err);
    }
    return DL_OK;
}

static int check_duplicates(const double *xyz, int32_t np, int periodic,
                            const double *box, dl_err *err)
{
    grid g;
    int rc = grid_setup(&g, xyz, np, periodic, box, err);
    if (rc != DL_OK)
        return rc;
    uint64_t size = 16;
    while (size < 2 * (uint64_t)np)
        size <<= 1;
    g.mask = size - 1;
    g.occ_mask = 8 * size - 1;
    g.key = malloc((size_t)np * 3 * sizeof *g.key);
    g.side = malloc((size_t)np * 3 * sizeof *g.side);
    g.next = malloc((size_t)np * sizeof *g.next);
    g.slot = malloc((size_t)size * sizeof *g.slot);
    g.occ = calloc((size_t)size / 8, sizeof *g.occ);
    if (g.key == NULL || g.side == NULL || g.next == NULL
        || g.slot == NULL || g.occ == NULL) {
        rc = dl_err_set(err, DL_ENOMEM, "points: out of memory checking "
                        "%d points for duplicates", (int)np);
        goto done;
    }
    memset(g.slot, 0xff, (size_t)size * sizeof *g.slot);
    rc = grid_fill(&g, np, err);
    for (int32_t i = 0; rc == DL_OK && i < np; i++)
        rc = grid_cross(&g, i, err);
done:
    free(g.key);
    free(g.side);
    free(g.next);
    free(g.slot);
    free(g.occ);
    return rc;
}

/* Exact: are a, b, c on one line? Their cross product vanishes, and each of
 * its components is a 2D orientation, which dl_orient3d gives exactly when
 * the triangle is lifted to z = 0 and the apex put above a at z = 1. */
static int collinear(const double *a, const double *b, const double *c)
{
    for (int j = 0; j < 3; j++) {
        int u = (j + 1) % 3, v = (j + 2) % 3;
        double pa[3] = { a[u], a[v], 0.0 }, pb[3] = { b[u], b[v], 0.0 };
        double pc[3] = { c[u], c[v], 0.0 }, top[3] = { a[u], a[v], 1.0 };
        if (dl_orient3d(pa, pb, pc, top) != 0)
            return 0;
    }
    return 1;
}

/* Index of the point farthest (max-norm) from point a. */
static int32_t farthest(const double *xyz, int32_t np, int32_t a)
{
    int32_t best = a;
    double bd = -1.0;
    for (int32_t i = 0; i < np; i++) {
        double d = 0.0;
        for (int j = 0; j < 3; j++) {
            double t = fabs(xyz[3 * (int64_t)i + j] - xyz[3 * (int64_t)a + j]);
            d = t > d ? t : d;
        }
        if (d > bd) {
            bd = d;
            best = i;
        }
    }
    return best;
}

/* Floating-point guesses for the third and fourth points: the largest
 * distance to the line p0 p1, then to the plane p0 p1 p2, in coordinates
 * scaled by |p1 - p0| so nothing overflows. which = 2 or 3. */
static int32_t best_guess(const double *xyz, int32_t np, const int32_t *p,
                          int which)
{
    const double *o = xyz + 3 * (int64_t)p[0];
    double s = 0.0, u[3], w[3] = { 0, 0, 0 }, n[3];
    for (int j = 0; j < 3; j++) {
        double t = fabs(xyz[3 * (int64_t)p[1] + j] - o[j]);
        s = t > s ? t : s;
    }
    for (int j = 0; j < 3; j++) {
        u[j] = (xyz[3 * (int64_t)p[1] + j] - o[j]) / s;
        if (which == 3)
            w[j] = (xyz[3 * (int64_t)p[2] + j] - o[j]) / s;
    }
    n[0] = u[1] * w[2] - u[2] * w[1];
    n[1] = u[2] * w[0] - u[0] * w[2];
    n[2] = u[0] * w[1] - u[1] * w[0];
    int32_t best = p[0];
    double bd = -1.0;
    for (int32_t i = 0; i < np; i++) {
        double v[3], d;
        for (int j = 0; j < 3; j++)
            v[j] = (xyz[3 * (int64_t)i + j] - o[j]) / s;
        if (which == 3) {
            d = fabs(n[0] * v[0] + n[1] * v[1] + n[2] * v[2]);
        } else {
            double c0 = u[1] * v[2] - u[2] * v[1];
            double c1 = u[2] * v[0] - u[0] * v[2];
            double c2 = u[0] * v[1] - u[1] * v[0];
            d = c0 * c0 + c1 * c1 + c2 * c2;
        }
        if (d > bd) {
            bd = d;
            best = i;
        }
    }
    return best;
}

/* Finds four affinely independent points, trying the floating-point guess
 * first and, when the exact test rejects it, every point in turn; the
 * points are distinct here (duplicates were refused before). */
static int check_affine(const double *xyz, int32_t np, dl_err *err)
{
    int32_t p[4] = { 0, farthest(xyz, np, 0), 0, 0 };
    const double *a = xyz, *b = xyz + 3 * (int64_t)p[1];
    p[2] = best_guess(xyz, np, p, 2);
    for (int32_t i = 0; collinear(a, b, xyz + 3 * (int64_t)p[2]); i++) {
        if (i == np)
            return dl_err_set(err, DL_EGEOM, "all %d points are collinear",
                              (int)np);
        p[2] = i;
    }
    const double *c = xyz + 3 * (int64_t)p[2];
    p[3] = best_guess(xyz, np, p, 3);
    for (int32_t i = 0;
         dl_orient3d(a, b, c, xyz + 3 * (int64_t)p[3]) == 0; i++) {
        if (i == np)
            return dl_err_set(err, DL_EGEOM, "all %d points are coplanar",
                              (int)np);
        p[3] = i;
    }
    return DL_OK;
}

int dl_validate_points(const double *xyz, int32_t np, int periodic,
                       const double box[3], dl_err *err)
{
    static const double unit[3] = { 1.0, 1.0, 1.0 };
    if (np < 4)
        return dl_err_set(err, DL_EINPUT, "need at least 4 points, got %d",
                          (int)np);
    if (xyz == NULL)
        return dl_err_set(err, DL_EINPUT, "points: missing (n_points = %d)",
                          (int)np);
    if (periodic && box == NULL)
        box = unit;
    for (int j = 0; periodic && j < 3; j++)
        if (!(box[j] > 0.0 && box[j] <= DL_COORD_MAX))
            return dl_err_set(err, DL_EINPUT, "box[%d] = %.17g: must be "
                              "positive, finite and at most %g", j, box[j],
                              DL_COORD_MAX);
    int rc = check_coords(xyz, np, periodic, box, err);
    if (rc == DL_OK)
        rc = check_duplicates(xyz, np, periodic, box, err);
    if (rc == DL_OK)
        rc = check_affine(xyz, np, err);
    return rc;
}
