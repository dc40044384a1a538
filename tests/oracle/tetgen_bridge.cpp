/* tetgen_bridge.cpp: the only C++ in desliver; wraps TetGen 1.5's library
 * call behind the C interface of tetgen_bridge.h.
 * Switches: Q quiet; J keep every input vertex in input order (no
 * jettisoning, so output indices are input indices); z 0-based indices.
 * No p/q/a: the plain Delaunay tetrahedralization of the points. */
#define TETLIBRARY
#include <tetgen.h>

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <new>

#include "tetgen_bridge.h"

static double now_seconds()
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* TetGen 1.5 lists each tet so that Shewchuk's orient3d(p0,p1,p2,p3) =
 * det[a-d; b-d; c-d] is negative, which is det[b-a; c-a; d-a] > 0: already
 * our convention, so no swap. Measured, not assumed: test_oracle checks
 * every tet's orientation exactly; flip this if a TetGen build differs. */
static const int TG_SWAP = 0;

static int copy_tets(const tetgenio &out, int32_t np, int32_t **tets,
                     int32_t *nt)
{
    int32_t n = out.numberoftetrahedra;
    if (n <= 0 || out.numberofcorners != 4 || out.tetrahedronlist == NULL)
        return -1;
    int32_t *t = (int32_t *)malloc((size_t)n * 4 * sizeof *t);
    if (t == NULL)
        return -1;
    for (int32_t i = 0; i < n; i++) {
        const int *s = out.tetrahedronlist + 4 * (size_t)i;
        for (int k = 0; k < 4; k++) {
            if (s[k] < 0 || s[k] >= np) {
                free(t);
                return -1;
            }
        }
        t[4 * i + 0] = TG_SWAP ? s[1] : s[0];
        t[4 * i + 1] = TG_SWAP ? s[0] : s[1];
        t[4 * i + 2] = s[2];
        t[4 * i + 3] = s[3];
    }
    *tets = t;
    *nt = n;
    return 0;
}

extern "C" int tg_delaunay(const double *xyz, int32_t np, int32_t **tets,
                           int32_t *nt, double *seconds)
{
    *tets = NULL;
    *nt = 0;
    if (seconds != NULL)
        *seconds = 0.0;
    if (np < 4 || xyz == NULL)
        return -1;
    int rc = -1;
    try {
        tetgenio in, out;
        in.firstnumber = 0;
        in.numberofpoints = np;
        in.pointlist = new REAL[3 * (size_t)np];
        memcpy(in.pointlist, xyz, 3 * (size_t)np * sizeof(double));
        char sw[] = "QJz";
        double t0 = now_seconds();
        tetrahedralize(sw, &in, &out);
        double t1 = now_seconds();
        if (seconds != NULL)
            *seconds = t1 - t0;
        rc = copy_tets(out, np, tets, nt);
    } catch (...) {
        /* TetGen reports failure by throwing (terminatetetgen under
         * TETLIBRARY); std::bad_alloc lands here too. */
        rc = -1;
    }
    return rc;
}
