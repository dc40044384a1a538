/* clean.h: the sliver-removal engine, the public contract of desliver's core.
 * dl_clean takes a point set (bounded, or periodic S0 + Z^3 in a box), moves
 * each point p by at most max_impact * N(p) (N(p): nearest-neighbour distance
 * in the ORIGINAL set) and returns the Delaunay triangulation of the moved
 * points with the quality before and after.
 * Deterministic: the same points and options give the same output, bit for
 * bit, whatever the number of threads. */
#ifndef DL_CLEAN_H
#define DL_CLEAN_H

#include <stdint.h>

#include "err.h"
#include "mesh.h"
#include "quality.h"

/* Progress callback: phase is a static string ("delaunay", "pass",
 * "repair", ...), fraction in [0,1] within that phase. Return non-zero to
 * cancel (dl_clean then returns DL_ECANCEL). Called from the calling thread
 * only. */
typedef int (*dl_progress_fn)(void *ctx, const char *phase, double fraction);

typedef struct dl_options {
    double max_impact;      /* phi: |p - p'| <= phi N(p); 0 <= phi < 0.5;
                               default 0.2 */
    double target_dihedral; /* degrees; stop repairing when every tet reaches
                               it; 0 (default): as high as time_limit allows */
    double time_limit;      /* seconds for the whole run, default 60, 0 for
                               none; the repair stops when it is reached.
                               Output is deterministic (same bits for any
                               thread count) unless the run stops on this
                               limit, which the result reports */
    uint64_t seed;          /* seeds the insertion order and candidate set */
    int threads;            /* 0 (default): all cores */
    int peel;               /* bounded sets: 1 peel hull slivers (default),
                               0 keep them; ignored when periodic */
    int snap_box;           /* bounded sets: 1 (default) moves the points
                               within their impact ball of a side of the
                               bounding box onto a plane there, so that the
                               side becomes a flat face and the slivers
                               under it go (box.c); 0 leaves the boundary as
                               it is; ignored when periodic */
    int pass;               /* 1 (default): the paper's pass (Section 5)
                               moves every point that lies in a forbidden
                               tube before the repair; 0: the repair starts
                               from the original points (snapped ones
                               excepted), which at 1M points is faster and
                               moves fewer points (README) */
    int periodic;           /* 0 bounded (default), 1 periodic */
    double box[3];          /* periodic cell, default 1,1,1 */
    int probe;              /* 1 (default): the repair scores a candidate by
                               probing its insertion, and makes only those
                               that may win; 0: makes every one (slower, the
                               same output bit for bit: a check of the
                               probe) */
    dl_progress_fn progress;/* may be NULL */
    void *progress_ctx;
} dl_options;

/* Fills o with the defaults above. [fails: none] */
void dl_options_default(dl_options *o);

/* Checks option values; the message names the option, e.g.
 * "max_impact = 0.7: must be in [0, 0.5)". [fails: input] */
int dl_options_validate(const dl_options *o, dl_err *err);

enum { DL_PHASE_NN, DL_PHASE_DELAUNAY, DL_PHASE_PASS, DL_PHASE_REBUILD,
       DL_PHASE_REPAIR, DL_PHASE_PEEL, DL_PHASE_OUTPUT, DL_N_PHASES };

typedef struct dl_result {
    dl_mesh mesh;            /* moved points (input order) and their Delaunay
                                tets (after peeling), owned */
    dl_quality before;       /* Delaunay of the original points */
    dl_quality after;        /* the output mesh */
    double max_impact_used;  /* max over p of |p - p'| / N(p) */
    int32_t n_moved;         /* points with p' != p */
    int32_t n_peeled;        /* hull tets removed by peeling */
    int32_t repair_rounds;   /* repair rounds run */
    int32_t repair_moves;    /* accepted repair moves (a pair counts 2) */
    int32_t repair_pairs;    /* of which moves of two points at once */
    const char *repair_stop; /* why the repair stopped (static string):
                                "target" reached, "ceiling" (no target,
                                and the worst tet reached 30 degrees),
                                "converged" (no progress in 5 rounds),
                                "time_limit", "round_limit" (1000 rounds),
                                or "none" (max_impact 0).
                                Only "time_limit"
                                makes the output depend on the machine. */
    int reverted;            /* 1: the moved points came out worse than the
                                original ones (a smaller worst angle and no
                                fewer tets below any threshold, as for an
                                already good grid), so the original points
                                and their Delaunay tets are returned */
    int threads;             /* threads actually used */
    double seconds[DL_N_PHASES]; /* wall time per phase */
    double seconds_total;
} dl_result;

/* Name of phase i ("nn", "delaunay", ...). [fails: none] */
const char *dl_phase_name(int i);

/* Runs the engine on np points xyz[3*np] (not modified, not retained).
 * On success res holds the output, to be freed by dl_result_free; on failure
 * res is zeroed. [fails: oom|input|geom|cancel] */
int dl_clean(const double *xyz, int32_t np, const dl_options *opt,
             dl_result *res, dl_err *err);

void dl_result_free(dl_result *res);

/* The Delaunay triangulation of the points alone (no perturbation), in the
 * same output form as dl_clean: bounded sets get the tets of the convex
 * hull, periodic sets each periodic tet once. [fails: oom|input|geom] */
int dl_delaunay(const double *xyz, int32_t np, int periodic,
                const double box[3], dl_mesh *out, dl_err *err);

/* Quality of any mesh (offsets applied for periodic ones), tets in order.
 * [fails: none] */
void dl_mesh_quality(const dl_mesh *m, dl_quality *q);

#endif
