/* tetgen_bridge.cpp: the only C++ in desliver; wraps TetGen 1.5's library
 * call behind the C interface of tetgen_bridge.h.
 * Switches: Q quiet; J keep every input vertex in input order (no
 * jettisoning, so output indices are input indices); z 0-based indices.
 * No p/q/a: the plain Delaunay tetrahedralization of the points, but for
 * tg_quality_cube, which meshes a cube as a mesh generator would. */
#define TETLIBRARY
#include <tetgen.h>

#include <stdio.h>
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

/* The cube as a piecewise linear complex: its 8 corners (bit k of i is
 * coordinate k) and its 6 square facets. */
static void cube_plc(tetgenio &in)
{
    static const int facet[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                    {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    in.firstnumber = 0;
    in.numberofpoints = 8;
    in.pointlist = new REAL[24];
    for (int i = 0; i < 8; i++)
        for (int k = 0; k < 3; k++)
            in.pointlist[3 * i + k] = (i >> k) & 1;
    in.numberoffacets = 6;
    in.facetlist = new tetgenio::facet[6];
    for (int f = 0; f < 6; f++) {
        tetgenio::facet *fa = &in.facetlist[f];
        tetgenio::init(fa);
        fa->numberofpolygons = 1;
        fa->polygonlist = new tetgenio::polygon[1];
        tetgenio::init(fa->polygonlist);
        fa->polygonlist[0].numberofvertices = 4;
        fa->polygonlist[0].vertexlist = new int[4];
        memcpy(fa->polygonlist[0].vertexlist, facet[f], sizeof facet[f]);
    }
}

extern "C" int tg_quality_cube(double max_volume, double **xyz, int32_t *np)
{
    *xyz = NULL;
    *np = 0;
    if (!(max_volume > 0))
        return -1;
    int rc = -1;
    try {
        tetgenio in, out;
        cube_plc(in);
        char sw[64];
        snprintf(sw, sizeof sw, "Qpq1.2a%.17g", max_volume);
        tetrahedralize(sw, &in, &out);
        int32_t n = out.numberofpoints;
        double *x = n >= 4 ? (double *)malloc(3 * (size_t)n * sizeof *x)
                           : NULL;
        if (x != NULL) {
            memcpy(x, out.pointlist, 3 * (size_t)n * sizeof *x);
            *xyz = x;
            *np = n;
            rc = 0;
        }
    } catch (...) {
        rc = -1;
    }
    return rc;
}
