/* predicates_internal.h: the exact paths of predicates.c, exposed only so
 * that tests/unit/test_predicates.c can check them against GMP on generic
 * inputs (the public predicates reach them only near degeneracies). Not
 * part of the core API; same argument conventions as predicates.h. */
#ifndef DL_PREDICATES_INTERNAL_H
#define DL_PREDICATES_INTERNAL_H

/* Exact sign of det[b-a; c-a; d-a]: from the differences when they are
 * exact doubles, else from the raw coordinates. [fails: none] */
int dl_pred_orient3d_exact(const double *a, const double *b,
                           const double *c, const double *d);

/* The same, always from the raw coordinates. [fails: none] */
int dl_pred_orient3d_raw(const double *a, const double *b, const double *c,
                         const double *d);

/* Exact dl_insphere (no filter), difference or raw form. [fails: none] */
int dl_pred_insphere_exact(const double *a, const double *b,
                           const double *c, const double *d,
                           const double *e);

/* Exact dl_insphere, always from the raw coordinates. [fails: none] */
int dl_pred_insphere_raw(const double *a, const double *b, const double *c,
                         const double *d, const double *e);

/* dl_incircle_sos without the tie-break: +1 inside, -1 outside, 0 on the
 * circle through the non-collinear a, b, c; p coplanar. [fails: none] */
int dl_pred_incircle_coplanar(const double *a, const double *b,
                              const double *c, const double *p);

#endif
