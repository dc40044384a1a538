/* exact.h: the oracle's own exact predicates, independent of core/: a
 * floating-point filter with a deliberately loose error bound (well above
 * Shewchuk's), falling back to GMP integer arithmetic on the doubles'
 * exact binary values. Signs are exact; nothing here is fast or clever. */
#ifndef DL_ORACLE_EXACT_H
#define DL_ORACLE_EXACT_H

/* Sign of det[b-a; c-a; d-a] (+1: abcd positively oriented). */
int ox_orient3d(const double *a, const double *b, const double *c,
                const double *d);

/* For abcd positively oriented: +1 when e is strictly inside the
 * circumsphere of abcd, -1 strictly outside, 0 on it. */
int ox_insphere(const double *a, const double *b, const double *c,
                const double *d, const double *e);

/* The same signs from GMP alone, no filter (to test the filter). */
int ox_orient3d_gmp(const double *a, const double *b, const double *c,
                    const double *d);
int ox_insphere_gmp(const double *a, const double *b, const double *c,
                    const double *d, const double *e);

/* A ball (ctr, *rad) that certainly contains the circumsphere of abcd,
 * tight up to a relative 1e-9: every point strictly inside the
 * circumsphere is inside it. Uses long double with an a-posteriori error
 * bound, and the exact (GMP) circumcentre when the tet is too flat for
 * that. Returns 0, or -1 when abcd is exactly flat. */
int ox_search_ball(const double *a, const double *b, const double *c,
                   const double *d, double ctr[3], double *rad);

#endif
