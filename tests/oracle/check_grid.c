/* check_grid.c: the checkers that need to find points near a place: empty
 * circumspheres and nearest-neighbour distances, on a uniform grid of about
 * two points per cell. Periodic sets: the grid covers the cell and a cell
 * index outside 0..g-1 stands for the translated copy (floor(i/g) boxes
 * away), so copies are never stored. */
#include <math.h>
#include <stdlib.h>

#include "check_internal.h"
#include "exact.h"

typedef struct grid {
    int periodic;
    int g[3];          /* cells per axis */
    double lo[3], h[3];/* origin and cell size */
    double box[3];
    const double *xyz;
    int32_t *start;    /* CSR: points of cell c are pts[start[c]..] */
    int32_t *pts;
} grid;

static int cell_of(const grid *gr, int j, double x)
{
    int i = (int)floor((x - gr->lo[j]) / gr->h[j]);
    return i < 0 ? 0 : i >= gr->g[j] ? gr->g[j] - 1 : i;
}

static int64_t cell_id(const grid *gr, const int *c)
{
    return ((int64_t)c[2] * gr->g[1] + c[1]) * gr->g[0] + c[0];
}

static void grid_free(grid *gr)
{
    free(gr->start);
    free(gr->pts);
}

/* Axis sizes for about np/2 cells of roughly cubic shape. */
static void grid_dims(grid *gr, int32_t np, const double *ext)
{
    double vol = ext[0] * ext[1] * ext[2], cells = np / 2.0 + 1.0;
    double h = cbrt(vol / cells);
    for (int j = 0; j < 3; j++) {
        double n = h > 0.0 ? ceil(ext[j] / h) : 1.0;
        gr->g[j] = n < 1.0 ? 1 : n > 512.0 ? 512 : (int)n;
        gr->h[j] = ext[j] > 0.0 ? ext[j] / gr->g[j] : 1.0;
    }
}

static int grid_build(grid *gr, const double *xyz, int32_t np, int periodic,
                      const double *box)
{
    double ext[3];
    gr->periodic = periodic;
    gr->xyz = xyz;
    for (int j = 0; j < 3; j++) {
        double lo = periodic ? 0.0 : xyz[j], hi = periodic ? box[j] : xyz[j];
        for (int32_t p = 0; p < np && !periodic; p++) {
            lo = fmin(lo, xyz[3 * p + j]);
            hi = fmax(hi, xyz[3 * p + j]);
        }
        gr->lo[j] = lo;
        ext[j] = hi - lo;
        gr->box[j] = periodic ? box[j] : 0.0;
    }
    grid_dims(gr, np, ext);
    int64_t nc = (int64_t)gr->g[0] * gr->g[1] * gr->g[2];
    gr->start = calloc((size_t)nc + 1, sizeof *gr->start);
    gr->pts = malloc((size_t)np * sizeof *gr->pts + 1);
    int32_t *cell = malloc((size_t)np * sizeof *cell + 1);
    if (gr->start == NULL || gr->pts == NULL || cell == NULL) {
        free(cell);
        grid_free(gr);
        return -1;
    }
    for (int32_t p = 0; p < np; p++) {
        int c[3];
        for (int j = 0; j < 3; j++)
            c[j] = cell_of(gr, j, xyz[3 * p + j]);
        cell[p] = (int32_t)cell_id(gr, c);
        gr->start[cell[p] + 1]++;
    }
    for (int64_t c = 0; c < nc; c++)
        gr->start[c + 1] += gr->start[c];
    for (int32_t p = 0; p < np; p++)
        gr->pts[gr->start[cell[p]]++] = p;
    for (int64_t c = nc; c > 0; c--)
        gr->start[c] = gr->start[c - 1];
    gr->start[0] = 0;
    free(cell);
    return 0;
}

/* Maps a possibly out-of-range cell index to the stored cell and the
 * translation k of the copy it stands for; 0 when outside (bounded). */
static int wrap_cell(const grid *gr, const int *ci, int *c, int *k)
{
    for (int j = 0; j < 3; j++) {
        int g = gr->g[j];
        if (!gr->periodic) {
            if (ci[j] < 0 || ci[j] >= g)
                return 0;
            c[j] = ci[j];
            k[j] = 0;
        } else {
            k[j] = ci[j] >= 0 ? ci[j] / g : -((-ci[j] + g - 1) / g);
            c[j] = ci[j] - k[j] * g;
        }
    }
    return 1;
}

/* Position of point q translated by k boxes, as core/mesh.h computes it. */
static void copy_pos(const grid *gr, int32_t q, const int *k, double *p)
{
    for (int j = 0; j < 3; j++) {
        p[j] = gr->xyz[3 * q + j];
        if (gr->periodic)
            p[j] += (double)k[j] * gr->box[j];
    }
}

/* Distance from x to the interval [a, b]. */
static double gap(double x, double a, double b)
{
    return x < a ? a - x : x > b ? x - b : 0.0;
}

/* floor((x - lo) / h) clamped to [a, b] before conversion, so that huge
 * spheres (flat hull tets) cannot overflow an int. */
static int cell_clamped(double x, double lo, double h, int a, int b)
{
    double i = floor((x - lo) / h);
    return !(i >= a) ? a : i > b ? b : (int)i;
}

/* One tet's circumsphere against the points of the grid cells it meets.
 * Returns 1 when some point (copy) is strictly inside, else 0. */
typedef struct tet_ball {
    double p[4][3];  /* vertex positions */
    int32_t v[4];    /* vertex indices */
    int k[4][3];     /* vertex offsets */
    double c[3], r;  /* search ball */
} tet_ball;

static int is_vertex(const tet_ball *tb, int32_t q, const int *k)
{
    for (int i = 0; i < 4; i++)
        if (tb->v[i] == q && tb->k[i][0] == k[0] && tb->k[i][1] == k[1]
            && tb->k[i][2] == k[2])
            return 1;
    return 0;
}

static int scan_cell(const grid *gr, const tet_ball *tb, const int *ci,
                     int32_t *hit)
{
    int c[3], k[3];
    if (!wrap_cell(gr, ci, c, k))
        return 0;
    int64_t id = cell_id(gr, c);
    long double r2 = (long double)tb->r * tb->r;
    for (int32_t s = gr->start[id]; s < gr->start[id + 1]; s++) {
        int32_t q = gr->pts[s];
        double pos[3];
        long double d2 = 0.0L;
        copy_pos(gr, q, k, pos);
        for (int j = 0; j < 3; j++) {
            long double t = (long double)pos[j] - tb->c[j];
            d2 += t * t;
        }
        if (d2 > r2 || is_vertex(tb, q, k))
            continue;
        if (ox_insphere(tb->p[0], tb->p[1], tb->p[2], tb->p[3], pos) > 0) {
            *hit = q;
            return 1;
        }
    }
    return 0;
}

/* Index range of the cells the interval [x - r, x + r] meets on axis j:
 * clamped to the grid when bounded, to three boxes around it when
 * periodic (wider is flagged by the caller). */
static void axis_range(const grid *gr, int j, double x, double r, int *i0,
                       int *i1)
{
    int g = gr->g[j];
    int a = gr->periodic ? -2 * g : 0, b = gr->periodic ? 3 * g : g - 1;
    *i0 = cell_clamped(x - r, gr->lo[j], gr->h[j], a, b);
    *i1 = cell_clamped(x + r, gr->lo[j], gr->h[j], a, b);
}

static int scan_ball(const grid *gr, const tet_ball *tb, int32_t *hit)
{
    int x0, x1, y0, y1;
    axis_range(gr, 0, tb->c[0], tb->r, &x0, &x1);
    axis_range(gr, 1, tb->c[1], tb->r, &y0, &y1);
    for (int ix = x0; ix <= x1; ix++) {
        double dx = gap(tb->c[0], gr->lo[0] + ix * gr->h[0],
                        gr->lo[0] + (ix + 1) * gr->h[0]);
        for (int iy = y0; iy <= y1; iy++) {
            double dy = gap(tb->c[1], gr->lo[1] + iy * gr->h[1],
                            gr->lo[1] + (iy + 1) * gr->h[1]);
            double rem = tb->r * tb->r - dx * dx - dy * dy;
            int z0, z1;
            if (rem < 0.0)
                continue;
            /* the sphere's z extent over this column, padded as the ball */
            axis_range(gr, 2, tb->c[2], sqrt(rem) + 1e-9 * tb->r, &z0, &z1);
            for (int iz = z0; iz <= z1; iz++) {
                int ci[3] = {ix, iy, iz};
                if (scan_cell(gr, tb, ci, hit))
                    return 1;
            }
        }
    }
    return 0;
}

static int ball_too_big(const grid *gr, const tet_ball *tb)
{
    if (!gr->periodic)
        return 0;
    for (int j = 0; j < 3; j++)
        if (!(tb->r < 1.5 * gr->box[j]))
            return 1;
    return 0;
}

long chk_empty_sphere(const dl_mesh *m, char *msg)
{
    long bad = 0;
    grid gr;
    if (grid_build(&gr, m->xyz, m->np, m->periodic, m->box) != 0)
        return -1;
    for (int32_t t = 0; t < m->nt; t++) {
        tet_ball tb;
        int32_t hit = -1;
        for (int i = 0; i < 4; i++) {
            tb.v[i] = m->tet[4 * t + i];
            for (int j = 0; j < 3; j++)
                tb.k[i][j] = m->periodic && m->offset != NULL
                           ? m->offset[12 * t + 3 * i + j] : 0;
            chk_vertex(m, t, i, tb.p[i]);
        }
        if (ox_search_ball(tb.p[0], tb.p[1], tb.p[2], tb.p[3], tb.c,
                           &tb.r) != 0) {
            chk_note_(msg, &bad, "tet %d: flat, no circumsphere", (int)t);
            continue;
        }
        if (ball_too_big(&gr, &tb)) {
            chk_note_(msg, &bad, "tet %d: circumradius %.17g exceeds 1.5 "
                      "box", (int)t, tb.r);
            continue;
        }
        if (scan_ball(&gr, &tb, &hit))
            chk_note_(msg, &bad, "tet %d (%d %d %d %d): point %d strictly "
                      "inside its circumsphere", (int)t, (int)tb.v[0],
                      (int)tb.v[1], (int)tb.v[2], (int)tb.v[3], (int)hit);
    }
    grid_free(&gr);
    return bad;
}

/* Squared distances from p's own position to the points of one cell. */
static void nn_cell(const grid *gr, int32_t p, const int *ci,
                    long double *best2)
{
    int c[3], k[3];
    if (!wrap_cell(gr, ci, c, k))
        return;
    int64_t id = cell_id(gr, c);
    const double *x = gr->xyz + 3 * p;
    for (int32_t s = gr->start[id]; s < gr->start[id + 1]; s++) {
        int32_t q = gr->pts[s];
        double pos[3];
        long double d2 = 0.0L;
        if (q == p && k[0] == 0 && k[1] == 0 && k[2] == 0)
            continue;
        copy_pos(gr, q, k, pos);
        for (int j = 0; j < 3; j++) {
            long double t = (long double)pos[j] - x[j];
            d2 += t * t;
        }
        if (d2 < *best2)
            *best2 = d2;
    }
}

/* Rings of cells at Chebyshev distance r around p's cell, until no cell
 * further out can hold a nearer point: a cell at ring r is at least
 * (r - 1) * min(h) away from p. */
static double nn_one(const grid *gr, int32_t p)
{
    int c0[3], gmax = 0;
    double hmin = fmin(gr->h[0], fmin(gr->h[1], gr->h[2]));
    long double best2 = INFINITY;
    for (int j = 0; j < 3; j++) {
        c0[j] = cell_of(gr, j, gr->xyz[3 * p + j]);
        gmax = gr->g[j] > gmax ? gr->g[j] : gmax;
    }
    if (gr->periodic) {
        /* p's own nearest copy, one box away along the shortest axis */
        double b = fmin(gr->box[0], fmin(gr->box[1], gr->box[2]));
        best2 = (long double)b * b;
    }
    for (int r = 0; r <= gmax + 1; r++) {
        long double reach = (long double)(r - 1) * hmin;
        if (r > 1 && best2 <= reach * reach)
            break;
        for (int dz = -r; dz <= r; dz++)
            for (int dy = -r; dy <= r; dy++) {
                int edge = abs(dz) == r || abs(dy) == r;
                for (int dx = -r; dx <= r; dx += edge ? 1 : 2 * r) {
                    int ci[3] = {c0[0] + dx, c0[1] + dy, c0[2] + dz};
                    nn_cell(gr, p, ci, &best2);
                    if (r == 0)
                        break;
                }
            }
    }
    return (double)sqrtl(best2);
}

int chk_nn(const double *xyz, int32_t np, int periodic, const double box[3],
           double *nn)
{
    grid gr;
    if (np < 2 || grid_build(&gr, xyz, np, periodic, box) != 0)
        return -1;
    for (int32_t p = 0; p < np; p++)
        nn[p] = nn_one(&gr, p);
    grid_free(&gr);
    return 0;
}

long chk_impact(const double *orig, const double *moved, int32_t np,
                int periodic, const double box[3], double phi,
                double *max_ratio, char *msg)
{
    long bad = 0;
    double worst = 0.0;
    double *nn = malloc((size_t)np * sizeof *nn + 1);
    if (nn == NULL || chk_nn(orig, np, periodic, box, nn) != 0) {
        free(nn);
        return -1;
    }
    for (int32_t p = 0; p < np; p++) {
        long double d2 = 0.0L;
        for (int j = 0; j < 3; j++) {
            long double d = (long double)moved[3 * p + j] - orig[3 * p + j];
            if (periodic) {
                if (!(moved[3 * p + j] >= 0.0 && moved[3 * p + j] < box[j]))
                    chk_note_(msg, &bad, "moved point %d: coordinate %d = "
                              "%.17g outside the box", (int)p, j,
                              moved[3 * p + j]);
                d -= box[j] * nearbyintl(d / box[j]);
            }
            d2 += d * d;
        }
        double dist = (double)sqrtl(d2), ratio = dist / nn[p];
        if (ratio > worst || ratio != ratio)
            worst = ratio;
        if (!(dist <= phi * nn[p] * (1.0 + 1e-12)))
            chk_note_(msg, &bad, "point %d moved by %.17g > phi * N(p) = "
                      "%.17g * %.17g", (int)p, dist, phi, nn[p]);
    }
    free(nn);
    if (max_ratio != NULL)
        *max_ratio = worst;
    return bad;
}
