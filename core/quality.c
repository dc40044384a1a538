/* quality.c: shape measures of tetrahedra and meshes (quality.h).
 * Dihedral angles come from the four outward face normals: the angle at an
 * edge is pi minus the angle between the normals of its two faces. With unit
 * normals n_i, n_j that angle theta satisfies |n_i + n_j| = 2 sin(theta/2)
 * and |n_i - n_j| = 2 cos(theta/2); these stay accurate for theta near 0 and
 * near 180 degrees, where acos of a dot product loses half the digits. */
#include "quality.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define RAD2DEG (180.0 / 3.14159265358979323846)

/* Edge vectors of tet abcd from a, scaled by an exact power of two (2^-ex)
 * when their magnitude is extreme, so that the degree-4 products below
 * neither overflow nor underflow. Returns 0 when all four points coincide. */
static int edge_vectors(const double *a, const double *b, const double *c,
                        const double *d, double e[3][3], int *ex)
{
    const double *p[3] = { b, c, d };
    double m = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            e[i][j] = p[i][j] - a[j];
            if (fabs(e[i][j]) > m)
                m = fabs(e[i][j]);
        }
    *ex = 0;
    if (!(m > 0.0))
        return 0;
    if (m < 0x1p-200 || m > 0x1p200) {
        frexp(m, ex);
        double f = ldexp(1.0, -*ex);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                e[i][j] *= f;
    }
    return 1;
}

static void cross3(const double *u, const double *v, double *r)
{
    r[0] = u[1] * v[2] - u[2] * v[1];
    r[1] = u[2] * v[0] - u[0] * v[2];
    r[2] = u[0] * v[1] - u[1] * v[0];
}

static double dot3(const double *u, const double *v)
{
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

/* Area vectors of the faces opposite a, b, c, d, from the edge vectors
 * e = (b-a, c-a, d-a). For det > 0 they point outward: vertex a lies on
 * the negative side of (c-b)x(d-b), b on the positive side of
 * (c-a)x(d-a), and so on. Inline: GCC kept it out of line otherwise, on
 * the repair's hot path (1-2% of its time at 100k points). */
static inline void face_vectors(const double e[3][3], double n[4][3])
{
    double bc[3], bd[3];
    for (int j = 0; j < 3; j++) {
        bc[j] = e[1][j] - e[0][j];
        bd[j] = e[2][j] - e[0][j];
    }
    cross3(bc, bd, n[0]);
    cross3(e[2], e[1], n[1]);
    cross3(e[0], e[2], n[2]);
    cross3(e[1], e[0], n[3]);
}

/* The permanent of |e|, which bounds the rounding of the determinant of
 * edge vectors e (Shewchuk 1997). */
static double permanent(const double e[3][3])
{
    return fabs(e[0][0]) * (fabs(e[1][1] * e[2][2]) + fabs(e[1][2] * e[2][1]))
         + fabs(e[0][1]) * (fabs(e[1][2] * e[2][0]) + fabs(e[1][0] * e[2][2]))
         + fabs(e[0][2]) * (fabs(e[1][0] * e[2][1]) + fabs(e[1][1] * e[2][0]));
}

/* The shape of one tet, shared by dl_tet_quality and dl_tet_min_dihedral so
 * that both report the same min dihedral bit for bit. */
typedef struct shape {
    double e[3][3];  /* edge vectors b-a, c-a, d-a (scaled by 2^-ex) */
    int ex;
    double nrm[4][3];/* area vectors of the faces opposite a, b, c, d */
    double unit[4][3];
    double det;      /* (b-a) . ((c-a) x (d-a)) = 6 V, scaled */
} shape;

/* Fills s; returns 0 when the tet is flat: coincident points, a face of
 * zero area, or a determinant whose sign rounding cannot decide (below the
 * forward error bound of orient3d, (7 + 56 eps) eps times its permanent,
 * Shewchuk 1997), in which case the angles are meaningless noise. */
static int shape_init(const double *a, const double *b, const double *c,
                      const double *d, shape *s)
{
    if (!edge_vectors(a, b, c, d, s->e, &s->ex))
        return 0;
    double (*e)[3] = s->e;
    face_vectors(e, s->nrm);
    s->det = -dot3(e[0], s->nrm[1]);
    double perm = permanent(e);
    if (!(fabs(s->det) > 8.0 * DBL_EPSILON * perm))
        return 0;
    for (int i = 0; i < 4; i++) {
        double n2 = dot3(s->nrm[i], s->nrm[i]);
        if (!(n2 > 0.0))
            return 0;
        double inv = 1.0 / sqrt(n2);
        for (int j = 0; j < 3; j++)
            s->unit[i][j] = s->nrm[i][j] * inv;
    }
    return 1;
}

/* The six pairs of faces; pair k meets at one edge. */
static const int face_pair[6][2] = {
    {0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}
};

/* Squared half-length of n_i + sign * n_j over the six face pairs: the
 * smallest one, sign = +1 gives sin^2(theta_min / 2), sign = -1 gives
 * cos^2(theta_max / 2). */
static double min_half_chord2(const shape *s, double sign)
{
    double best = 1.0;
    for (int k = 0; k < 6; k++) {
        const double *u = s->unit[face_pair[k][0]];
        const double *v = s->unit[face_pair[k][1]];
        double x = u[0] + sign * v[0], y = u[1] + sign * v[1];
        double z = u[2] + sign * v[2];
        double h = 0.25 * (x * x + y * y + z * z);
        if (h < best)
            best = h;
    }
    return best;
}

/* Both of min_half_chord2's values in one pass over the pairs: *sum with
 * sign +1, *diff with sign -1. The same bits, as 1 * v is v and u + -v is
 * u - v exactly. */
static void min_half_chords2(const shape *s, double *sum, double *diff)
{
    double bs = 1.0, bd = 1.0;
    for (int k = 0; k < 6; k++) {
        const double *u = s->unit[face_pair[k][0]];
        const double *v = s->unit[face_pair[k][1]];
        double x = u[0] + v[0], y = u[1] + v[1], z = u[2] + v[2];
        double h = 0.25 * (x * x + y * y + z * z);
        if (h < bs)
            bs = h;
        x = u[0] - v[0];
        y = u[1] - v[1];
        z = u[2] - v[2];
        h = 0.25 * (x * x + y * y + z * z);
        if (h < bd)
            bd = h;
    }
    *sum = bs;
    *diff = bd;
}

static double half_angle_deg(double h2)
{
    double r = sqrt(h2);
    return 2.0 * asin(r < 1.0 ? r : 1.0) * RAD2DEG;
}

double dl_tet_min_dihedral(const double *a, const double *b, const double *c,
                           const double *d)
{
    shape s;
    if (!shape_init(a, b, c, d, &s))
        return 0.0;
    return half_angle_deg(min_half_chord2(&s, 1.0));
}

/* The dihedral angle theta at the edge shared by faces i and j satisfies
 * sin theta = 6V |e| / (|n_i| |n_j|) for area vectors n (twice the face
 * areas) and 6V = det: squared, a test needs no root, no division and no
 * arc sine. sin^2 theta > s2 for all six edges puts every angle strictly
 * between the bar and its supplement, so the smallest above the bar.
 * It answers only where dl_tet_min_dihedral must agree whatever the
 * vertex order it rounds in: a bar of 0.5 to 60 degrees, a margin of 1e-9
 * in s2, a determinant 1250 times further from its error bound than
 * shape_init asks, and coordinate spans of 2^-60 to 2^60, where the
 * degree-8 products stay normal without scaling. */
#define CLEAR_MARGIN 1e-9
#define CLEAR_SPAN 0x1p60
#define CLEAR_S2_LO 7.6e-5 /* sin^2(0.5 degrees) = 7.615e-5 */
#define CLEAR_S2_HI 0.75   /* sin^2(60 degrees) */

double dl_clear_bar(double deg)
{
    if (!(deg >= 0.5 && deg <= 60.0))
        return 0.0; /* sin^2 is not monotone past 90: no bar there */
    double s = sin(deg * (3.14159265358979323846 / 180.0));
    return s * s;
}

int dl_tet_dihedrals_clear(const double *a, const double *b, const double *c,
                           const double *d, double s2)
{
    if (!(s2 >= CLEAR_S2_LO && s2 <= CLEAR_S2_HI))
        return 0;
    const double *p[3] = { b, c, d };
    double e[3][3], m = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            e[i][j] = p[i][j] - a[j];
            m = fmax(m, fabs(e[i][j]));
        }
    if (!(m > 1.0 / CLEAR_SPAN && m < CLEAR_SPAN))
        return 0;
    double bc[3], bd[3], cd[3], n[4][3];
    for (int j = 0; j < 3; j++) {
        bc[j] = e[1][j] - e[0][j];
        bd[j] = e[2][j] - e[0][j];
        cd[j] = e[2][j] - e[1][j];
    }
    face_vectors(e, n);
    double det = -dot3(e[0], n[1]);
    double perm = permanent(e);
    if (!(fabs(det) > 1e4 * DBL_EPSILON * perm))
        return 0;
    /* faces i and j meet at the edge between the other two vertices:
     * (2,3) at ab, (1,3) at ac, (1,2) at ad, (0,3) at bc, (0,2) at bd,
     * (0,1) at cd */
    const double *edge[6] = { e[0], e[1], e[2], bc, bd, cd };
    static const int fi[6] = { 2, 1, 1, 0, 0, 0 };
    static const int fj[6] = { 3, 3, 2, 3, 2, 1 };
    double n2[4];
    for (int i = 0; i < 4; i++)
        n2[i] = dot3(n[i], n[i]);
    double det2 = det * det, bar = s2 * (1.0 + CLEAR_MARGIN);
    for (int k = 0; k < 6; k++)
        if (!(det2 * dot3(edge[k], edge[k]) > bar * (n2[fi[k]] * n2[fj[k]])))
            return 0;
    return 1;
}

/* Shortest squared edge length, in the scaled units of s. */
static double shortest_edge2(const shape *s)
{
    const double (*e)[3] = s->e;
    double best = dot3(e[0], e[0]);
    double t = dot3(e[1], e[1]);
    best = t < best ? t : best;
    t = dot3(e[2], e[2]);
    best = t < best ? t : best;
    for (int i = 0; i < 3; i++)
        for (int k = i + 1; k < 3; k++) {
            double x = e[k][0] - e[i][0], y = e[k][1] - e[i][1];
            double z = e[k][2] - e[i][2];
            t = x * x + y * y + z * z;
            best = t < best ? t : best;
        }
    return best;
}

/* Squared circumradius: the centre, relative to a, is
 * (|u|^2 v x w + |v|^2 w x u + |w|^2 u x v) / (2 det) for edges u, v, w. */
static double circumradius2(const shape *s)
{
    const double (*e)[3] = s->e;
    double l0 = dot3(e[0], e[0]), l1 = dot3(e[1], e[1]);
    double l2 = dot3(e[2], e[2]);
    double o[3];
    for (int j = 0; j < 3; j++)
        o[j] = -(l0 * s->nrm[1][j] + l1 * s->nrm[2][j] + l2 * s->nrm[3][j])
               / (2.0 * s->det);
    return dot3(o, o);
}

void dl_tet_quality(const double *a, const double *b, const double *c,
                    const double *d, dl_tetq *q)
{
    shape s;
    if (!shape_init(a, b, c, d, &s)) {
        q->min_dihedral = 0.0;
        q->max_dihedral = 180.0;
        q->sigma = q->sigma_norm = q->volume = 0.0;
        q->rho = INFINITY;
        return;
    }
    double sum, diff;
    min_half_chords2(&s, &sum, &diff);
    q->min_dihedral = half_angle_deg(sum);
    q->max_dihedral = 180.0 - half_angle_deg(diff);
    double l2 = shortest_edge2(&s);
    double l = sqrt(l2);
    q->sigma = s.det / 6.0 / (l2 * l);
    q->sigma_norm = q->sigma / DL_SIGMA_REGULAR;
    q->rho = sqrt(circumradius2(&s) / l2);
    /* ldexp by 0 is the identity: only scaled tets need the call */
    q->volume = s.ex != 0 ? ldexp(s.det / 6.0, 3 * s.ex) : s.det / 6.0;
}

void dl_quality_init(dl_quality *q)
{
    memset(q, 0, sizeof *q);
}

static void stat_add(dl_stat *st, double *sum, double v, int first)
{
    if (first || v < st->min)
        st->min = v;
    if (first || v > st->max)
        st->max = v;
    *sum += v;
}

/* Bin of v in n bins of width 1/scale from 0: negatives and NaN clamp to
 * the first bin, values at or past the upper edge go in the last. The test
 * is done in double before the conversion, which would be undefined for
 * +inf (rho of a flat tet). */
static int bin_of(double v, double scale, int n)
{
    double x = v * scale;
    if (!(x >= 1.0))
        return 0;
    if (x >= (double)n)
        return n - 1;
    return (int)x;
}

void dl_quality_add(dl_quality *q, const dl_tetq *t)
{
    int first = q->n_tets == 0;
    stat_add(&q->min_dihedral, &q->sum_[0], t->min_dihedral, first);
    stat_add(&q->max_dihedral, &q->sum_[1], t->max_dihedral, first);
    stat_add(&q->sigma, &q->sum_[2], t->sigma, first);
    stat_add(&q->sigma_norm, &q->sum_[3], t->sigma_norm, first);
    stat_add(&q->rho, &q->sum_[4], t->rho, first);
    q->n_tets++;
    for (int i = 0; i < DL_N_THRESHOLDS; i++)
        if (t->min_dihedral < dl_quality_threshold(i))
            q->below[i]++;
    q->hist_dihedral[bin_of(t->min_dihedral, 1.0, DL_HIST_DIHEDRAL)]++;
    q->hist_sigma[bin_of(t->sigma_norm, 1.0 / DL_HIST_SIGMA_WIDTH,
                         DL_HIST_SIGMA)]++;
    q->hist_rho[bin_of(t->rho, 10.0, DL_HIST_RHO)]++;
}

void dl_quality_finish(dl_quality *q)
{
    dl_stat *st[5] = { &q->min_dihedral, &q->max_dihedral, &q->sigma,
                       &q->sigma_norm, &q->rho };
    for (int i = 0; i < 5; i++) {
        if (q->n_tets == 0) {
            st[i]->min = st[i]->max = st[i]->mean = 0.0;
            continue;
        }
        st[i]->mean = q->sum_[i] / (double)q->n_tets;
    }
}

double dl_quality_threshold(int i)
{
    static const double thr[DL_N_THRESHOLDS] = DL_THRESHOLDS;
    if (i < 0 || i >= DL_N_THRESHOLDS)
        return 0.0;
    return thr[i];
}
