/* torus.h: the forbidden regions of the paper's Torus Lemma. A tet pqrs is
 * a sliver only when p lies close to the circumcircle of qrs, so the
 * distance from a candidate position to the circles of the triangles around
 * a point says how safe the position is. The pass places points outside
 * every tube around those circles (perturb.c); the repair tries the
 * candidates farthest from them first (repair.c). Inline: the pass calls
 * the clearance tens of millions of times at 1M points. */
#ifndef DL_TORUS_H
#define DL_TORUS_H

#include <math.h>

/* Tube radius as a fraction of the circle's radius: a candidate closer than
 * DL_TORUS_TAU * Y to the circle of qrs is forbidden. Measured
 * (BENCHMARKS.md). */
#define DL_TORUS_TAU 0.3

typedef struct dl_circle {
    double c[3], n[3], r; /* centre, unit normal, radius */
    double ir2;           /* 1 / r^2: the scans multiply, not divide */
} dl_circle;

/* The circumcircle of triangle abc; 0 when abc is degenerate. */
static inline int dl_circle_of(const double *a, const double *b,
                               const double *c, dl_circle *out)
{
    double u[3], v[3], w[3];
    for (int j = 0; j < 3; j++) {
        u[j] = a[j] - c[j];
        v[j] = b[j] - c[j];
    }
    w[0] = u[1] * v[2] - u[2] * v[1];
    w[1] = u[2] * v[0] - u[0] * v[2];
    w[2] = u[0] * v[1] - u[1] * v[0];
    double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if (!(ww > 0))
        return 0;
    double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    double vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    double s[3];
    for (int j = 0; j < 3; j++)
        s[j] = uu * v[j] - vv * u[j];
    double x[3] = {s[1] * w[2] - s[2] * w[1], s[2] * w[0] - s[0] * w[2],
                   s[0] * w[1] - s[1] * w[0]};
    double nw = sqrt(ww);
    for (int j = 0; j < 3; j++) {
        out->c[j] = c[j] + x[j] / (2 * ww);
        out->n[j] = w[j] / nw;
    }
    out->r = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) / (2 * ww);
    out->ir2 = 1 / (out->r * out->r);
    return 1;
}

/* The squared distance from x to the circle: with h the height of x over
 * the circle's plane and rr the in-plane distance to the circle,
 * h^2 + rr^2. */
static inline double dl_circle_dist2(const dl_circle *k, const double *x)
{
    double d[3] = {x[0] - k->c[0], x[1] - k->c[1], x[2] - k->c[2]};
    double h = d[0] * k->n[0] + d[1] * k->n[1] + d[2] * k->n[2];
    double q[3] = {d[0] - h * k->n[0], d[1] - h * k->n[1],
                   d[2] - h * k->n[2]};
    double rr = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - k->r;
    return h * h + rr * rr;
}

/* The distance from x to the circle, divided by its radius. */
static inline double dl_circle_clearance(const dl_circle *k, const double *x)
{
    return sqrt(dl_circle_dist2(k, x) * k->ir2);
}

/* The least clearance of x from the circles c[0..n), or, once it falls to
 * floor or below, the first value that did; *at (when at is not NULL)
 * receives the index of the circle that gave the answer (-1 for none). A
 * min, so a full scan gives the same bits in any order of the circles. */
static inline double dl_circles_clearance(const dl_circle *c, int n,
                                          const double *x, double floor,
                                          int *at)
{
    /* squared clearances, rooted when the min falls (a few times a scan)
     * instead of two roots and a division per circle: the 1M pass 5%
     * faster. The root of the min is the min of the roots. */
    double score = INFINITY;
    int by = -1;
    for (int q = 0; q < n; q++) {
        double s = dl_circle_dist2(&c[q], x) * c[q].ir2;
        if (s < score) {
            score = s;
            by = q;
            if (sqrt(s) <= floor)
                break;
        }
    }
    if (at != NULL)
        *at = by;
    return sqrt(score);
}

/* Can the tube around k meet the ball of radius reach around x? Only then
 * can it matter for a point whose candidates lie in that ball. */
static inline int dl_circle_reaches(const dl_circle *k, const double *x,
                                    double reach)
{
    double far = DL_TORUS_TAU * k->r + reach;
    return dl_circle_dist2(k, x) < far * far;
}

#endif
