/* predicates.h: exact geometric predicates, thread-safe, no global state.
 * Each predicate first evaluates in floating point with an error bound derived
 * from the magnitudes of its own arguments (a per-call filter, so no
 * exactinit-style global is needed) and falls back to exact expansion
 * arithmetic when the sign is uncertain. The results are exact signs.
 * Inputs must be finite with |coordinate| <= DL_COORD_MAX, so that no exact
 * product overflows or underflows (api/ validates this). */
#ifndef DL_PREDICATES_H
#define DL_PREDICATES_H

#define DL_COORD_MAX 1e30

/* Sign of det[b-a; c-a; d-a]: +1 when d lies on the side of plane abc toward
 * which (b-a)x(c-a) points, so tet abcd is positively oriented; 0 when the
 * four points are coplanar. [fails: none] */
int dl_orient3d(const double *a, const double *b, const double *c,
                const double *d);

/* For abcd positively oriented: +1 when e lies strictly inside the
 * circumsphere of abcd, -1 strictly outside, 0 on it. [fails: none] */
int dl_insphere(const double *a, const double *b, const double *c,
                const double *d, const double *e);

/* As dl_insphere, but never 0 for five distinct points: a tie is broken by
 * symbolic perturbation of the lifted coordinate, the perturbation order being
 * the lexicographic (x, then y, then z) order of the points (Devillers and
 * Teillaud 2011), so the answer depends only on the coordinates and every
 * Delaunay triangulation built with it is unique. Requires
 * dl_orient3d(a,b,c,d) > 0. [fails: none] */
int dl_insphere_sos(const double *a, const double *b, const double *c,
                    const double *d, const double *e);

/* A tet's circumsphere set up for many insphere tests against it: a probe
 * tests the same tets around a hole once per candidate position. With
 * vertex a as the origin, the insphere determinant of abcd and x is
 * -(o |y|^2 + g . y), y = x - a: o and g depend on the tet alone, so a test
 * costs a dozen products instead of the determinant's sixty. */
typedef struct dl_sphere {
    double a[3];
    double o, g[3];   /* o = det[b-a; c-a; d-a], g: the lifted minors */
    double op, gp[3]; /* the same on absolute values: the error's scale */
} dl_sphere;

/* Sets up s for tet abcd (any orientation). [fails: none] */
void dl_sphere_init(dl_sphere *s, const double *a, const double *b,
                    const double *c, const double *d);

/* dl_insphere(a, b, c, d, x) for the tet of s when the floating-point
 * filter can tell it (+1 or -1), else 0: then ask dl_insphere or
 * dl_insphere_sos. [fails: none] */
int dl_sphere_side(const dl_sphere *s, const double *x);

/* For p coplanar with the non-collinear triangle abc: +1 when p is inside the
 * circumcircle of abc, -1 outside, with ties broken by the same symbolic
 * perturbation as dl_insphere_sos (it decides conflicts of points coplanar
 * with a convex-hull face, consistently with dl_insphere_sos). [fails: none] */
int dl_incircle_sos(const double *a, const double *b, const double *c,
                    const double *p);

/* Orientation of p, q, r within their common plane, projected on the
 * coordinate plane where it is non-degenerate; sign relative to that
 * projection: +1, -1 or 0 (collinear). Two calls on points of one plane are
 * comparable. [fails: none] */
int dl_orient_coplanar(const double *p, const double *q, const double *r);

/* Lexicographic comparison of points: -1, 0, +1. [fails: none] */
int dl_lex_cmp(const double *a, const double *b);

/* Added by the predicates module (see predicates.c): nonzero coordinates
 * must also satisfy |coordinate| >= DL_COORD_MIN. Below it, products of
 * degree 5 of coordinate differences can underflow, and then neither the
 * filter's error bound nor the exact expansions hold. api/ should reject
 * (or flush to 0) smaller nonzero values. */
#define DL_COORD_MIN 1e-30

#endif
