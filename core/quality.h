/* quality.h: shape measures of tetrahedra and of whole meshes.
 * All measures the paper uses: sigma = V/L^3 (L the shortest edge), the
 * radius-edge ratio rho = R/L (Ratio Property), dihedral angles. Kept together
 * (as MMG keeps its quality functions) so every report uses one definition. */
#ifndef DL_QUALITY_H
#define DL_QUALITY_H

#include <stdint.h>

/* sigma of the regular tetrahedron, 1/(6*sqrt(2)): sigma_norm = sigma/this. */
#define DL_SIGMA_REGULAR 0.11785113019775792

typedef struct dl_tetq {
    double min_dihedral; /* smallest of the six dihedral angles, degrees */
    double max_dihedral; /* largest, degrees */
    double sigma;        /* signed volume / (shortest edge)^3 */
    double sigma_norm;   /* sigma / DL_SIGMA_REGULAR: 1 for a regular tet */
    double rho;          /* circumradius / shortest edge; +inf when flat */
    double volume;       /* signed volume, > 0 for positive orientation */
} dl_tetq;

/* Computes every measure of tet abcd. A flat tet gets min dihedral 0, max
 * 180, sigma 0 and rho +inf. [fails: none] */
void dl_tet_quality(const double *a, const double *b, const double *c,
                    const double *d, dl_tetq *q);

/* Only the smallest dihedral angle in degrees (the hot path of the
 * perturbation engine: no square roots beyond the face normals).
 * [fails: none] */
double dl_tet_min_dihedral(const double *a, const double *b, const double *c,
                           const double *d);

/* Is every dihedral angle of tet abcd certainly above the angle bar whose
 * squared sine is s2, and below 180 - bar? Then dl_tet_min_dihedral is
 * above bar too, in whatever order it is given the vertices. 0 when not,
 * or when the test cannot tell (bars outside 0.5-60 degrees, a margin of
 * 1e-9 in s2, nearly flat tets, extreme coordinates): the caller then
 * measures the tet. A filter for the engine's hot path, with no root and
 * no arc sine. [fails: none] */
int dl_tet_dihedrals_clear(const double *a, const double *b, const double *c,
                           const double *d, double s2);

/* The s2 that dl_tet_dihedrals_clear takes for a bar of deg degrees:
 * sin^2(deg) for bars of 0.5-60 degrees, 0 (never clear) elsewhere, so
 * that an obtuse bar cannot pass for its supplement. [fails: none] */
double dl_clear_bar(double deg);

/* Histogram layout, fixed so that reports can be compared. */
#define DL_HIST_DIHEDRAL 90  /* min dihedral: 1-degree bins over [0, 90) */
#define DL_HIST_SIGMA 50     /* sigma_norm: bins of 0.1 over [0, 5); >= 5 in
                                last (a regular tet is 1; well-shaped tets
                                with one short edge reach 2 to 4) */
#define DL_HIST_SIGMA_WIDTH 0.1
#define DL_HIST_RHO 50       /* rho: bins of 0.1 over [0, 5); >= 5 in last */
#define DL_HIST_RHO_WIDTH 0.1
#define DL_N_THRESHOLDS 4    /* counts of tets with min dihedral below these: */
#define DL_THRESHOLDS {5.0, 10.0, 15.0, 20.0}

typedef struct dl_stat {
    double min, max, mean; /* over all tets; 0 when there are none */
} dl_stat;

typedef struct dl_quality {
    int64_t n_tets;
    dl_stat min_dihedral;  /* of the per-tet min dihedral angle */
    dl_stat max_dihedral;  /* of the per-tet max dihedral angle */
    dl_stat sigma, sigma_norm, rho;
    int64_t below[DL_N_THRESHOLDS];   /* tets with min dihedral < 5,10,15,20 */
    int64_t hist_dihedral[DL_HIST_DIHEDRAL];
    int64_t hist_sigma[DL_HIST_SIGMA];
    int64_t hist_rho[DL_HIST_RHO];
    double sum_[5];        /* running sums for the means; private */
} dl_quality;

/* Accumulation: init, add each tet in a fixed order, finish (computes the
 * means). The order of additions fixes the rounding of the means, so callers
 * that want bit-identical reports add in tet order. [fails: none] */
void dl_quality_init(dl_quality *q);
void dl_quality_add(dl_quality *q, const dl_tetq *t);
void dl_quality_finish(dl_quality *q);

/* Threshold value of below[i] (5, 10, 15, 20). [fails: none] */
double dl_quality_threshold(int i);

#endif
