/* clean.c: the engine's driver (dl_clean) and the plain Delaunay entry
 * point; see clean.h. Phases: Delaunay of the originals, N(p), the pass,
 * Delaunay of the moved points, repair, peeling, export. */
#include "clean.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "engine_internal.h"
#include "order.h"
#include "validate.h"

static const char *phase_names[DL_N_PHASES] = {
    "nn", "delaunay", "pass", "rebuild", "repair", "peel", "output"};

const char *dl_phase_name(int i)
{
    return i >= 0 && i < DL_N_PHASES ? phase_names[i] : "?";
}

void dl_options_default(dl_options *o)
{
    memset(o, 0, sizeof *o);
    o->max_impact = 0.2;
    o->target_dihedral = 0;
    o->time_limit = 60;
    o->seed = 1;
    o->threads = 0;
    o->peel = 1;
    o->snap_box = 1;
    o->pass = 1;
    o->periodic = 0;
    o->box[0] = o->box[1] = o->box[2] = 1;
    o->probe = 1;
}

int dl_options_validate(const dl_options *o, dl_err *err)
{
    if (!(o->max_impact >= 0 && o->max_impact < 0.5))
        return dl_err_set(err, DL_EINPUT, "max_impact = %.17g: must be in "
                          "[0, 0.5)", o->max_impact);
    if (!(o->target_dihedral >= 0 && o->target_dihedral < 70.5))
        return dl_err_set(err, DL_EINPUT, "target_dihedral = %.17g: must be "
                          "in [0, 70.5) degrees", o->target_dihedral);
    if (!(o->time_limit >= 0 && o->time_limit <= 1e7))
        return dl_err_set(err, DL_EINPUT, "time_limit = %.17g: must be in "
                          "[0, 1e7] seconds (0: none)", o->time_limit);
    if (o->threads < 0 || o->threads > 256)
        return dl_err_set(err, DL_EINPUT, "threads = %d: must be in [0, 256]"
                          " (0: all cores)", o->threads);
    if (o->peel != 0 && o->peel != 1)
        return dl_err_set(err, DL_EINPUT, "peel = %d: must be 0 or 1",
                          o->peel);
    if (o->snap_box != 0 && o->snap_box != 1)
        return dl_err_set(err, DL_EINPUT, "snap_box = %d: must be 0 or 1",
                          o->snap_box);
    if (o->pass != 0 && o->pass != 1)
        return dl_err_set(err, DL_EINPUT, "pass = %d: must be 0 or 1",
                          o->pass);
    for (int j = 0; o->periodic && j < 3; j++)
        if (!(o->box[j] > 0 && o->box[j] <= 1e30))
            return dl_err_set(err, DL_EINPUT, "box[%d] = %.17g: must be a "
                              "positive number", j, o->box[j]);
    return DL_OK;
}

/* A block of tets measured in parallel: tets first.. of a mesh, or slots
 * first.. of a space, of which only the canonical tets count, placed as
 * dl_space_export would place them (the same bits, without the copy). */
typedef struct qblock {
    const dl_mesh *m;
    const dl_space *sp;
    int32_t first;
    dl_tetq *out;
    uint8_t *use;
} qblock;

static void quality_task(void *arg, int32_t k)
{
    qblock *b = arg;
    int32_t t = b->first + k;
    double p[4][3];
    b->use[k] = b->m != NULL || dl_space_canonical(b->sp, t);
    if (!b->use[k])
        return;
    for (int j = 0; j < 4; j++) {
        if (b->m != NULL) {
            dl_mesh_vertex(b->m, t, j, p[j]);
            continue;
        }
        int32_t v = dl_tri_tets(b->sp->tri)[4 * (size_t)t + j];
        memcpy(p[j], dl_tri_xyz(b->sp->tri) + 3 * (size_t)v, sizeof p[j]);
    }
    dl_tet_quality(p[0], p[1], p[2], p[3], &b->out[k]);
}

/* Per-tet measures of m (or of sp's canonical tets when m is NULL) in
 * parallel, block by block; accumulated in tet order so that the means
 * are the same bits whatever the thread count. */
static void quality_threads(const dl_mesh *m, const dl_space *sp,
                            int threads, dl_quality *q)
{
    enum { SMALL = 1 << 10, LARGE = 1 << 16 };
    dl_tetq small[SMALL];
    uint8_t small_use[SMALL];
    int32_t total = m != NULL ? m->nt : dl_tri_nslots(sp->tri);
    int32_t block = total > SMALL ? LARGE : SMALL;
    dl_tetq *buf = block == LARGE ? malloc(LARGE * sizeof *buf) : small;
    uint8_t *use = block == LARGE ? malloc(LARGE) : small_use;
    if (buf == NULL || use == NULL) {
        if (buf != small)
            free(buf);
        if (use != small_use)
            free(use);
        buf = small;
        use = small_use;
        block = SMALL;
    }
    dl_quality_init(q);
    for (int32_t first = 0; first < total; first += block) {
        int32_t n = total - first < block ? total - first : block;
        qblock b = {m, sp, first, buf, use};
        dl_parallel_for(threads, n, quality_task, &b);
        for (int32_t k = 0; k < n; k++)
            if (use[k])
                dl_quality_add(q, &buf[k]);
    }
    dl_quality_finish(q);
    if (buf != small) {
        free(buf);
        free(use);
    }
}

static int count_threads(int requested)
{
    if (requested > 0)
        return requested;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > 64 ? 64 : (int)n;
}

void dl_mesh_quality(const dl_mesh *m, dl_quality *q)
{
    quality_threads(m, NULL, count_threads(0), q);
}

/* The points renumbered along a Hilbert curve: internal point i is the
 * caller's point (*perm)[i]. Every phase walks points in index order, and
 * this makes that walk coherent in memory. */
static int hilbert_copy(const double *xyz, int32_t np, int threads,
                        double **out, int32_t **perm, dl_err *err)
{
    *out = malloc((size_t)np * 3 * sizeof **out);
    *perm = malloc((size_t)np * sizeof **perm);
    if (*out == NULL || *perm == NULL ||
        dl_order_hilbert(xyz, np, threads, *perm) != DL_OK) {
        free(*out);
        free(*perm);
        *out = NULL;
        *perm = NULL;
        return dl_err_set(err, DL_ENOMEM, "out of memory for %d points",
                          (int)np);
    }
    for (int32_t i = 0; i < np; i++)
        memcpy(*out + 3 * (size_t)i, xyz + 3 * (size_t)(*perm)[i],
               3 * sizeof **out);
    return DL_OK;
}

int dl_delaunay(const double *xyz, int32_t np, int periodic,
                const double box[3], dl_mesh *out, dl_err *err)
{
    static const double unit[3] = {1, 1, 1};
    memset(out, 0, sizeof *out);
    if (box == NULL)
        box = unit;
    int rc = dl_validate_points(xyz, np, periodic, box, err);
    double *sorted = NULL;
    int32_t *perm = NULL;
    if (rc == DL_OK)
        rc = hilbert_copy(xyz, np, count_threads(0), &sorted, &perm, err);
    if (rc != DL_OK)
        return rc;
    dl_space sp;
    rc = dl_space_build(&sp, sorted, np, periodic, box, 1, count_threads(0),
                        err);
    sp.label = perm;
    if (rc == DL_OK)
        rc = dl_space_export(&sp, NULL, out, err);
    dl_space_free(&sp);
    free(sorted);
    free(perm);
    return rc;
}

/* ---------- the driver ---------- */

typedef struct run {
    dl_engine e;
    dl_result *res;
    double t_phase;
    int32_t *perm;     /* internal point i is the caller's perm[i] */
} run;

static void phase_done(run *r, int phase)
{
    double now = dl_engine_now();
    r->res->seconds[phase] += now - r->t_phase;
    r->t_phase = now;
}

static int progress(const run *r, const char *phase, double f)
{
    const dl_options *o = r->e.opt;
    if (o->progress && o->progress(o->progress_ctx, phase, f))
        return dl_err_set(r->e.err, DL_ECANCEL, "canceled during %s", phase);
    return DL_OK;
}

static void impact_stats(run *r)
{
    dl_engine *e = &r->e;
    double worst = 0;
    int32_t moved = 0;
    for (int32_t i = 0; i < e->n; i++) {
        const double *a = e->orig + 3 * (size_t)i, *b = e->cur + 3 * (size_t)i;
        double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) +
                        (a[1] - b[1]) * (a[1] - b[1]) +
                        (a[2] - b[2]) * (a[2] - b[2]));
        if (d > 0)
            moved++;
        if (e->nn[i] > 0 && d / e->nn[i] > worst)
            worst = d / e->nn[i];
    }
    r->res->max_impact_used = worst;
    r->res->n_moved = moved;
}

/* The output mesh (the canonical tets not skipped) and its quality; with
 * sort, the tets go out in canonical order (dl_mesh_sort), not in slot
 * order. */
static int export_mesh(const dl_space *sp, const uint8_t *skip, int threads,
                       int sort, dl_quality *q, dl_mesh *out, dl_err *err)
{
    int rc = dl_space_export(sp, skip, out, err);
    if (rc == DL_OK && sort && (rc = dl_mesh_sort(out, threads)) != DL_OK) {
        rc = dl_err_set(err, rc, "out of memory sorting %d tets",
                        (int)out->nt);
        dl_mesh_free(out);
    }
    if (rc == DL_OK)
        quality_threads(out, NULL, threads, q);
    return rc;
}

/* Did the moves make things worse than the original points? A smaller
 * worst angle and no fewer tets below any threshold: a set that was good
 * to begin with (a grid: cospherical everywhere, so the pass moves every
 * point) must not come back worse than it went in. */
static int worse(const dl_quality *after, const dl_quality *before)
{
    if (after->min_dihedral.min >= before->min_dihedral.min)
        return 0;
    for (int i = 0; i < DL_N_THRESHOLDS; i++)
        if (after->below[i] < before->below[i])
            return 0;
    return 1;
}

/* Back to the original points and their Delaunay tets (built with the
 * seed of quality.before, so they are those tets). */
static int back_to_original(run *r, const double *xyz)
{
    dl_engine *e = &r->e;
    const dl_options *o = e->opt;
    dl_mesh_free(&r->res->mesh);
    dl_space_free(&e->sp);
    free(e->skin);
    e->skin = NULL;
    memcpy(e->cur, xyz, (size_t)e->n * 3 * sizeof *e->cur);
    r->res->reverted = 1;
    r->res->n_peeled = 0;
    int rc = dl_space_build(&e->sp, xyz, e->n, o->periodic, o->box, 1,
                            e->threads, e->err);
    e->sp.label = r->perm;
    phase_done(r, DL_PHASE_REBUILD);
    return rc;
}

static int finish(run *r, const double *xyz);

static int run_phases(run *r, const double *xyz)
{
    dl_engine *e = &r->e;
    const dl_options *o = e->opt;
    dl_err *err = e->err;
    /* seed 1, as dl_delaunay: quality.before is then the quality of
     * dl_delaunay of the same points, to the last bit */
    int rc = dl_space_build(&e->sp, xyz, e->n, o->periodic, o->box, 1,
                            e->threads, err);
    e->sp.label = r->perm;
    if (rc != DL_OK)
        return rc;
    quality_threads(NULL, &e->sp, e->threads, &r->res->before);
    phase_done(r, DL_PHASE_DELAUNAY);
    dl_engine_nn(e);
    if (!o->periodic && (rc = dl_box_faces(e)) != DL_OK)
        return dl_err_set(err, rc, "out of memory for %d points", (int)e->n);
    phase_done(r, DL_PHASE_NN);
    double goal = o->target_dihedral > 0 ? o->target_dihedral
                                         : DL_REPAIR_CEILING;
    if (r->res->before.min_dihedral.min >= goal) {
        /* nothing to do: no point moves */
        e->repair_stop = o->target_dihedral > 0 ? "target" : "ceiling";
        return finish(r, xyz);
    }
    if ((rc = progress(r, "pass", 0)) != DL_OK)
        return rc;
    int pass = e->phi > 0 && o->pass;
    if (pass && (rc = dl_pass_run(e)) != DL_OK)
        return rc == DL_ECANCEL
                   ? dl_err_set(err, rc, "canceled during pass")
                   : dl_err_set(err, rc, "out of memory in the pass");
    phase_done(r, DL_PHASE_PASS);
    /* without the pass only snapping moves points before the repair: the
     * first build still holds when nothing snapped (with phi 0 nothing
     * moves either, but its output has always listed the tets in the
     * rebuild's order, with the caller's seed) */
    if (pass || e->phi == 0 || e->home != NULL)
        rc = dl_space_rebuild(&e->sp, e->cur, o->seed, err);
    else
        dl_space_settle(&e->sp);
    if (rc != DL_OK)
        return rc;
    phase_done(r, DL_PHASE_REBUILD);
    if (e->phi > 0 && (rc = dl_repair_run(e)) != DL_OK)
        return dl_err_set(err, rc, "repair failed: %s", dl_strerror(rc));
    if ((rc = dl_space_verify(&e->sp, err)) != DL_OK)
        return rc;
    phase_done(r, DL_PHASE_REPAIR);
    return finish(r, xyz);
}

/* With snapped faces, the floor of peeling's bar: the target, or
 * the sliver bar, or below it the worst tet the repair kept (below it when
 * the time limit cut the repair short): a bar above the tets inside would
 * eat into them, layer after layer (a 1M jittered cube at 9 degrees: 3.8%
 * peeled, in 149 s). */
static double peel_floor(const dl_engine *e)
{
    if (e->home == NULL)
        return 0;
    if (e->opt->target_dihedral > 0)
        return e->opt->target_dihedral;
    double w = e->repair_worst;
    return w > 0 && w < DL_SLIVER_DIHEDRAL ? w : DL_SLIVER_DIHEDRAL;
}

/* Peeling, then the output mesh and its quality. */
static int output(run *r)
{
    dl_engine *e = &r->e;
    const dl_options *o = e->opt;
    int rc;
    uint8_t *skip = calloc((size_t)dl_tri_nslots(e->sp.tri) + 1, 1);
    if (skip == NULL)
        return dl_err_set(e->err, DL_ENOMEM, "out of memory peeling");
    dl_peel_rules rules = {o->target_dihedral, peel_floor(e),
                           e->home != NULL, e->skin};
    if (!o->periodic && o->peel &&
        (rc = dl_peel(&e->sp, &rules, e->threads, skip,
                      &r->res->n_peeled))) {
        free(skip);
        return dl_err_set(e->err, rc, "out of memory peeling");
    }
    phase_done(r, DL_PHASE_PEEL);
    /* after repair moves the slots depend on the thread count (each
     * thread moved points in its own copy): canonical order then; a fresh
     * build (no move, or reverted) is in an order of its own already */
    int sort = e->repair_moves > 0 && !r->res->reverted;
    rc = export_mesh(&e->sp, skip, e->threads, sort, &r->res->after,
                     &r->res->mesh, e->err);
    free(skip);
    return rc;
}

/* The output, or the original points' when the moves made things worse. */
static int finish(run *r, const double *xyz)
{
    int rc = output(r);
    if (rc == DL_OK && worse(&r->res->after, &r->res->before) &&
        (rc = back_to_original(r, xyz)) == DL_OK)
        rc = output(r);
    impact_stats(r);
    phase_done(r, DL_PHASE_OUTPUT);
    return rc;
}


int dl_clean(const double *xyz, int32_t np, const dl_options *opt,
             dl_result *res, dl_err *err)
{
    memset(res, 0, sizeof *res);
    int rc = dl_options_validate(opt, err);
    if (rc == DL_OK)
        rc = dl_validate_points(xyz, np, opt->periodic, opt->box, err);
    if (rc != DL_OK)
        return rc;
    run r;
    memset(&r, 0, sizeof r);
    r.res = res;
    dl_engine *e = &r.e;
    e->opt = opt;
    e->n = np;
    e->phi = opt->max_impact;
    e->threads = count_threads(opt->threads);
    e->err = err;
    e->t_start = r.t_phase = dl_engine_now();
    double *sorted = NULL;
    rc = hilbert_copy(xyz, np, e->threads, &sorted, &r.perm, err);
    e->orig = sorted;
    e->cur = malloc((size_t)np * 3 * sizeof *e->cur);
    e->nn = malloc((size_t)np * sizeof *e->nn);
    if (rc == DL_OK && (e->cur == NULL || e->nn == NULL))
        rc = dl_err_set(err, DL_ENOMEM, "out of memory for %d points",
                        (int)np);
    if (rc == DL_OK) {
        memcpy(e->cur, sorted, (size_t)np * 3 * sizeof *e->cur);
        rc = run_phases(&r, sorted);
    }
    res->threads = e->threads;
    res->repair_rounds = e->repair_rounds;
    res->repair_moves = e->repair_moves;
    res->repair_pairs = e->repair_pairs;
    res->repair_stop = e->repair_stop ? e->repair_stop : "none";
    res->seconds_total = dl_engine_now() - e->t_start;
    dl_space_free(&e->sp);
    free(e->cur);
    free(e->nn);
    free(e->skin);
    free(e->fix);
    free(e->home);
    free(sorted);
    free(r.perm);
    if (rc != DL_OK) {
        dl_result_free(res);
        memset(res, 0, sizeof *res);
    }
    return rc;
}

void dl_result_free(dl_result *res)
{
    if (res != NULL)
        dl_mesh_free(&res->mesh);
}
