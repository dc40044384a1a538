/* candidates.c: where the pass and the repair try to put a point. A fixed
 * set of offsets in the unit ball (deterministic, so results do not depend
 * on anything but the input and the seed), turned by a per-point rotation
 * so that neighbouring points do not try aligned positions. */
#include <math.h>

#include "engine_internal.h"
#include "order.h"

/* Shells of a spherical Fibonacci lattice at radii 1/4 .. 1, more points on
 * outer shells (roughly even density), and the origin first. */
void dl_candidates(double cand[DL_NCAND][3])
{
    static const int per_shell[4] = {5, 10, 18, 30};
    const double golden = M_PI * (3.0 - sqrt(5.0));
    int k = 0;
    cand[k][0] = cand[k][1] = cand[k][2] = 0;
    k++;
    for (int s = 0; s < 4; s++) {
        double r = (s + 1) / 4.0;
        int m = per_shell[s];
        for (int i = 0; i < m; i++) {
            double z = 1 - (2.0 * i + 1) / m;
            double rr = sqrt(1 - z * z), a = golden * i + s;
            cand[k][0] = r * rr * cos(a);
            cand[k][1] = r * rr * sin(a);
            cand[k][2] = r * z;
            k++;
        }
    }
}

void dl_candidate_rotation(uint64_t seed, int32_t i, double rot[9])
{
    uint64_t st = seed * 0x9E3779B97F4A7C15ull + (uint64_t)i;
    double q[4], nq = 0;
    for (int k = 0; k < 4; k++) {
        q[k] = (double)(dl_order_rand(&st) >> 11) * 0x1.0p-53 * 2 - 1;
        nq += q[k] * q[k];
    }
    nq = sqrt(nq);
    if (nq < 1e-3) {
        q[0] = 1; q[1] = q[2] = q[3] = 0; nq = 1;
    }
    double w = q[0] / nq, x = q[1] / nq, y = q[2] / nq, z = q[3] / nq;
    rot[0] = 1 - 2 * (y * y + z * z);
    rot[1] = 2 * (x * y - z * w);
    rot[2] = 2 * (x * z + y * w);
    rot[3] = 2 * (x * y + z * w);
    rot[4] = 1 - 2 * (x * x + z * z);
    rot[5] = 2 * (y * z - x * w);
    rot[6] = 2 * (x * z - y * w);
    rot[7] = 2 * (y * z + x * w);
    rot[8] = 1 - 2 * (x * x + y * y);
}
