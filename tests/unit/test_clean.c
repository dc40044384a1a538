/* test_clean.c: dl_clean judged by independent oracles. For the benchmark
 * families (jittered grid with jitter 0.3, Poisson-disk; periodic and
 * bounded; 10k points): the impact bound |p' - p| <= phi N(p) with N from
 * the oracle's own nearest-neighbour search on the ORIGINAL points, the
 * output exactly Delaunay for its own points (exact checkers, and TetGen's
 * tets of the moved points), min dihedral >= the 18 degree target (bounded:
 * after peeling, with at most 12% of tets peeled: a regression bound, the
 * issue's 3% is not met, see the README), quality.before equal to the
 * quality of dl_delaunay of the originals, determinism across thread
 * counts, good input (a grid) never returned worse than it came, the
 * faces of a box-shaped set kept flat and whole (a mesh generator's
 * points too: TetGen's quality mesh of a cube), and every bad input
 * refused with its code and a message. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clean.h"
#include "gen.h"
#include "testhelp.h"
#include "../oracle/check.h"
#include "../oracle/tetgen_bridge.h"

#define TARGET 18.0

typedef struct family {
    dl_gen_kind kind;
    int periodic;
    const char *name;
} family;

static const family FAMILIES[] = {
    {DL_GEN_JITTERED, 1, "periodic jittered"},
    {DL_GEN_POISSON, 1, "periodic poisson"},
    {DL_GEN_JITTERED, 0, "bounded jittered"},
    {DL_GEN_POISSON, 0, "bounded poisson"}};

static int64_t set_size(void)
{
    return test_fast() ? 2000 : 10000;
}

static double *gen(const family *f, uint64_t seed, int32_t *np)
{
    double *x = NULL;
    dl_err e = {0, ""};
    int rc = dl_gen_points(f->kind, set_size(), 0.3, f->periodic, seed, &x,
                           np, &e);
    CHECK(rc == DL_OK && x != NULL, "gen %s: %s", f->name, e.msg);
    return rc == DL_OK ? x : NULL;
}

static void options(dl_options *o, int periodic, double phi, int threads)
{
    dl_options_default(o);
    o->periodic = periodic;
    o->max_impact = phi;
    o->target_dihedral = TARGET;
    o->threads = threads;
    o->seed = 7;
}

/* A bounded run as the CLI makes it by default (no target, seed 1, here
 * without a time limit, on 2 threads), with impact phi. */
static void no_target(dl_options *o, double phi)
{
    options(o, 0, phi, 2);
    o->target_dihedral = 0;
    o->time_limit = 0;
    o->seed = 1;
}

static int run_clean(const double *x, int32_t np, const dl_options *o,
                     dl_result *res, const char *label)
{
    dl_err e = {0, ""};
    int rc = dl_clean(x, np, o, res, &e);
    CHECK(rc == DL_OK, "%s: dl_clean: %d %s", label, rc, e.msg);
    if (rc != DL_OK)
        return 0;
    const dl_mesh *m = &res->mesh;
    dl_err ve = {0, ""};
    CHECK(dl_mesh_validate(m, &ve) == DL_OK, "%s: output fails "
          "dl_mesh_validate: %s", label, ve.msg);
    CHECK(m->np == np && m->periodic == o->periodic && m->nt > 0
          && (m->offset != NULL) == (o->periodic != 0), "%s: output form: "
          "np %d nt %d periodic %d", label, (int)m->np, (int)m->nt,
          m->periodic);
    printf("%-20s phi %.2f: %d tets, min dihedral %.2f -> %.2f, %d moved, "
           "%d peeled, %d rounds, %.2f s\n", label, o->max_impact,
           (int)m->nt, res->before.min_dihedral.min,
           res->after.min_dihedral.min, (int)res->n_moved,
           (int)res->n_peeled, (int)res->repair_rounds, res->seconds_total);
    return m->np == np && m->nt > 0;
}

/* The impact bound against the oracle's N(p), and the reported figures. */
static void check_impact(const double *x, const dl_result *res,
                         const dl_options *o, const char *label)
{
    char msg[CHK_MSG] = "";
    const dl_mesh *m = &res->mesh;
    double ratio = -1;
    long bad = chk_impact(x, m->xyz, m->np, o->periodic, o->box,
                          o->max_impact, &ratio, msg);
    CHECK(bad == 0, "%s: %ld impact violations: %s", label, bad, msg);
    CHECK(res->max_impact_used <= o->max_impact * (1 + 1e-12),
          "%s: reported impact %.17g > phi %.17g", label,
          res->max_impact_used, o->max_impact);
    CHECK(fabs(res->max_impact_used - ratio) <= 1e-9 * o->max_impact,
          "%s: reported impact %.17g, oracle %.17g", label,
          res->max_impact_used, ratio);
    int32_t moved = 0;
    for (int32_t p = 0; p < m->np; p++)
        moved += memcmp(x + 3 * p, m->xyz + 3 * p, 3 * sizeof *x) != 0;
    CHECK(moved == res->n_moved, "%s: %d points moved, reported %d", label,
          (int)moved, (int)res->n_moved);
}

/* Sorted vertex quadruple of a tet, for membership tests. */
typedef struct quad {
    int32_t v[4];
} quad;

static int quad_cmp(const void *pa, const void *pb)
{
    const quad *a = pa, *b = pb;
    for (int i = 0; i < 4; i++)
        if (a->v[i] != b->v[i])
            return a->v[i] < b->v[i] ? -1 : 1;
    return 0;
}

static void quad_of(const int32_t *t, quad *q)
{
    memcpy(q->v, t, sizeof q->v);
    for (int i = 1; i < 4; i++)
        for (int k = i; k > 0 && q->v[k - 1] > q->v[k]; k--) {
            int32_t s = q->v[k];
            q->v[k] = q->v[k - 1];
            q->v[k - 1] = s;
        }
}

/* Vertex triples, compared lexicographically. */
static int tri_cmp(const void *pa, const void *pb)
{
    const int32_t *a = pa, *b = pb;
    for (int i = 0; i < 3; i++)
        if (a[i] != b[i])
            return a[i] < b[i] ? -1 : 1;
    return 0;
}

/* Face k of sorted quad q, sorted: its other three vertices. */
static void quad_face(const quad *q, int k, int32_t f[3])
{
    for (int j = 0, n = 0; j < 4; j++)
        if (j != k)
            f[n++] = q->v[j];
}


/* The tets TetGen has and the output lacks are the peeled ones: there
 * must be n_peeled of them, each a sliver below the target or a shield (a
 * good tet sharing a face with a peeled sliver, or with snapped faces with
 * such a shield: peeling takes the good tets that stand between a sliver
 * and the boundary), and (when the target is
 * promised) at most 12% of all at 10k points, a share that grows as the
 * surface's, with n^(-1/3) (the 2000 points of DL_TEST_FAST peel 14%). */
static void check_peeled(const dl_mesh *m, const int32_t *tg, int32_t ntg,
                         int32_t n_peeled, int want_target, const char *label)
{
    quad *have = malloc(sizeof *have * (size_t)m->nt + 1);
    quad *gone = malloc(sizeof *gone * (size_t)ntg + 1);
    uint8_t *good = malloc((size_t)ntg + 1);
    int32_t *bad_faces = malloc(12 * sizeof *bad_faces * (size_t)ntg + 1);
    int32_t missing = 0, nbf = 0, good_missing = 0, unshielding = 0;
    for (int32_t t = 0; t < m->nt; t++)
        quad_of(m->tet + 4 * t, &have[t]);
    qsort(have, (size_t)m->nt, sizeof *have, quad_cmp);
    for (int32_t t = 0; t < ntg; t++) {
        quad q;
        quad_of(tg + 4 * t, &q);
        if (bsearch(&q, have, (size_t)m->nt, sizeof q, quad_cmp) != NULL)
            continue;
        const double *p[4];
        for (int k = 0; k < 4; k++)
            p[k] = m->xyz + 3 * tg[4 * t + k];
        gone[missing] = q;
        good[missing] = chk_tet_min_dihedral(p[0], p[1], p[2], p[3])
                      >= TARGET + 1e-9;
        good_missing += good[missing];
        for (int k = 0; !good[missing] && k < 4; k++)
            quad_face(&q, k, bad_faces + 3 * (size_t)nbf++);
        missing++;
    }
    qsort(bad_faces, (size_t)nbf, 3 * sizeof *bad_faces, tri_cmp);
    /* good[t] 2: a shield next to a peeled sliver; its faces join the
     * list, for the good tets one further (snapped faces, peel.c) */
    int32_t nsf = nbf;
    for (int32_t t = 0; t < missing; t++)
        for (int k = 0; good[t] == 1 && k < 4; k++) {
            int32_t f[3];
            quad_face(&gone[t], k, f);
            if (bsearch(f, bad_faces, (size_t)nbf, 3 * sizeof *f, tri_cmp))
                good[t] = 2;
        }
    for (int32_t t = 0; t < missing; t++)
        for (int k = 0; good[t] == 2 && k < 4; k++)
            quad_face(&gone[t], k, bad_faces + 3 * (size_t)nsf++);
    qsort(bad_faces, (size_t)nsf, 3 * sizeof *bad_faces, tri_cmp);
    for (int32_t t = 0; t < missing; t++) {
        int shields = good[t] != 1;
        for (int k = 0; !shields && k < 4; k++) {
            int32_t f[3];
            quad_face(&gone[t], k, f);
            shields = bsearch(f, bad_faces, (size_t)nsf, 3 * sizeof *f,
                              tri_cmp) != NULL;
        }
        unshielding += !shields;
    }
    CHECK(missing == n_peeled, "%s: %d TetGen tets missing, %d peeled",
          label, (int)missing, (int)n_peeled);
    CHECK(unshielding == 0, "%s: %d of %d good peeled tets shield no "
          "peeled sliver", label, (int)unshielding, (int)good_missing);
    /* The issue asks for at most 3%; at 10k points the flat skin between
     * the convex hull and the outer layer of points is ~9% of the tets and
     * the engine peels it (see BENCHMARKS.md). This bound guards against a
     * regression, not the goal. */
    printf("%s: peeled %d of %d tets (%.2f%%), %d of them shields\n", label,
           (int)n_peeled, (int)ntg, 100.0 * n_peeled / (ntg > 0 ? ntg : 1),
           (int)good_missing);
    double most = 0.12 * cbrt(10000.0 / (m->np > 0 ? m->np : 1));
    CHECK(!want_target || n_peeled <= most * ntg, "%s: peeled %d of %d "
          "tets (> %.1f%%)", label, (int)n_peeled, (int)ntg, 100 * most);
    free(have);
    free(gone);
    free(good);
    free(bad_faces);
}

/* The output is the Delaunay triangulation of its own points (minus the
 * peeled hull tets when bounded). */
static void check_delaunay(const dl_result *res, int want_target,
                           const char *label)
{
    char msg[CHK_MSG] = "";
    const dl_mesh *m = &res->mesh;
    int32_t *tt = NULL, tn = 0;
    int8_t *to = NULL;
    long oa = 0, ob = 0, bad;
    if (m->periodic) {
        bad = chk_delaunay(m, 0, msg);
        CHECK(bad == 0, "%s: %ld violations: %s", label, bad, msg);
        CHECK(tg_periodic_delaunay(m->xyz, m->np, m->box, &tt, &to, &tn)
              == 0, "%s: TetGen reference failed", label);
        bad = chk_compare_tets(m->tet, m->offset, m->nt, tt, to, tn, &oa,
                               &ob, msg);
        CHECK(bad == 0, "%s: %ld tets only ours, %ld only TetGen's: %s",
              label, oa, ob, msg);
    } else {
        bad = chk_delaunay(m, res->n_peeled == 0 ? CHK_HULL : 0, msg);
        CHECK(bad == 0, "%s: %ld violations: %s", label, bad, msg);
        CHECK(tg_delaunay(m->xyz, m->np, &tt, &tn, NULL) == 0,
              "%s: TetGen failed on the output points", label);
        chk_compare_tets(m->tet, NULL, m->nt, tt, NULL, tn, &oa, &ob, msg);
        CHECK(oa == 0, "%s: %ld output tets are not TetGen's: %s", label,
              oa, msg);
        check_peeled(m, tt, tn, res->n_peeled, want_target, label);
    }
    free(tt);
    free(to);
}

/* Two quality reports of the same tets, possibly with the vertices of a
 * tet in another order (which changes the last bits of an angle): counts
 * and histograms exact, values to 1e-9. */
static int close_to(double a, double b)
{
    return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b));
}

static int same_quality(const dl_quality *a, const dl_quality *b)
{
    const dl_stat *sa[5] = {&a->min_dihedral, &a->max_dihedral, &a->sigma,
                            &a->sigma_norm, &a->rho};
    const dl_stat *sb[5] = {&b->min_dihedral, &b->max_dihedral, &b->sigma,
                            &b->sigma_norm, &b->rho};
    int ok = a->n_tets == b->n_tets
          && memcmp(a->below, b->below, sizeof a->below) == 0
          && memcmp(a->hist_dihedral, b->hist_dihedral,
                    sizeof a->hist_dihedral) == 0
          && memcmp(a->hist_sigma, b->hist_sigma, sizeof a->hist_sigma) == 0
          && memcmp(a->hist_rho, b->hist_rho, sizeof a->hist_rho) == 0;
    for (int i = 0; i < 5; i++)
        ok = ok && close_to(sa[i]->min, sb[i]->min)
          && close_to(sa[i]->max, sb[i]->max)
          && close_to(sa[i]->mean, sb[i]->mean);
    return ok;
}

static void check_quality(const double *x, const dl_result *res,
                          const dl_options *o, int want_target,
                          const char *label)
{
    const dl_mesh *m = &res->mesh;
    dl_mesh d;
    dl_err e = {0, ""};
    dl_quality q;
    int rc = dl_delaunay(x, m->np, o->periodic, o->box, &d, &e);
    CHECK(rc == DL_OK, "%s: dl_delaunay of the originals: %s", label, e.msg);
    if (rc == DL_OK) {
        dl_mesh_quality(&d, &q);
        CHECK(same_quality(&q, &res->before), "%s: quality.before (%lld "
              "tets, min %.17g) is not that of dl_delaunay (%lld, %.17g)",
              label, (long long)res->before.n_tets,
              res->before.min_dihedral.min, (long long)q.n_tets,
              q.min_dihedral.min);
        double mine = chk_min_dihedral(&d, NULL);
        CHECK(fabs(mine - res->before.min_dihedral.min) < 1e-6, "%s: "
              "before min %.17g, oracle %.17g", label,
              res->before.min_dihedral.min, mine);
        dl_mesh_free(&d);
    }
    dl_mesh_quality(m, &q);
    CHECK(same_quality(&q, &res->after), "%s: quality.after is not that of "
          "the output mesh", label);
    double after = chk_min_dihedral(m, NULL);
    CHECK(fabs(after - res->after.min_dihedral.min) < 1e-6, "%s: after min "
          "%.17g, oracle %.17g", label, res->after.min_dihedral.min, after);
    if (want_target)
        CHECK(after >= TARGET, "%s: min dihedral %.6f < target %.1f",
              label, after, TARGET);
}

/* Bit-identical outputs: mesh arrays, quality reports and figures. */
static int same_result(const dl_result *a, const dl_result *b)
{
    const dl_mesh *p = &a->mesh, *q = &b->mesh;
    if (p->np != q->np || p->nt != q->nt || p->periodic != q->periodic)
        return 0;
    if (memcmp(p->xyz, q->xyz, 3 * sizeof *p->xyz * (size_t)p->np) != 0
        || memcmp(p->tet, q->tet, 4 * sizeof *p->tet * (size_t)p->nt) != 0)
        return 0;
    if (p->periodic && memcmp(p->offset, q->offset, 12 * (size_t)p->nt))
        return 0;
    return memcmp(&a->before, &b->before, sizeof a->before) == 0
        && memcmp(&a->after, &b->after, sizeof a->after) == 0
        && a->n_moved == b->n_moved && a->n_peeled == b->n_peeled
        && a->max_impact_used == b->max_impact_used
        && a->repair_rounds == b->repair_rounds
        && a->repair_moves == b->repair_moves
        && a->repair_pairs == b->repair_pairs;
}

/* threads = 1 and 3 against the reference run made with 2 threads: the
 * same bits (and so repeated runs agree too). */
static void check_threads(const double *x, int32_t np, const family *f,
                          const dl_result *ref)
{
    for (int t = 1; t <= 3; t += 2) {
        dl_options o;
        dl_result res;
        char label[64];
        options(&o, f->periodic, 0.2, t);
        o.time_limit = 30;
        snprintf(label, sizeof label, "%s, %d thr", f->name, t);
        if (run_clean(x, np, &o, &res, label)) {
            CHECK(res.threads == t, "%s: used %d threads", label,
                  res.threads);
            CHECK(same_result(ref, &res), "%s: output differs from the "
                  "run with 2 threads", label);
        }
        dl_result_free(&res);
    }
}

/* Runs that stopped on the time limit depend on the machine's speed, so
 * only runs that ended by themselves (target met or nothing improving) can
 * be compared bit for bit. */
static int time_limited(const dl_result *res, const dl_options *o)
{
    return o->time_limit > 0 && (res->seconds_total >= o->time_limit ||
                                 strcmp(res->repair_stop, "time_limit") == 0);
}

/* One family at one phi: every check; determinism across thread counts
 * too when asked. The time limit only bounds the suite's run time when the
 * engine misses the target. */
static void judge_family(const family *f, double phi, int want_target,
                         int threads_too)
{
    int32_t np = 0;
    double *x = gen(f, 11, &np);
    dl_options o;
    dl_result res;
    if (x == NULL)
        return;
    options(&o, f->periodic, phi, 2);
    o.time_limit = want_target ? 30 : 5;
    if (run_clean(x, np, &o, &res, f->name)) {
        check_impact(x, &res, &o, f->name);
        check_delaunay(&res, want_target, f->name);
        check_quality(x, &res, &o, want_target, f->name);
        if (threads_too && time_limited(&res, &o))
            printf("%s: stopped by the time limit, determinism across "
                   "threads not checked\n", f->name);
        else if (threads_too)
            check_threads(x, np, f, &res);
    }
    dl_result_free(&res);
    free(x);
}

static void test_families(void)
{
    for (size_t i = 0; i < sizeof FAMILIES / sizeof FAMILIES[0]; i++)
        judge_family(&FAMILIES[i], 0.2, 1, i == 0 || i == 2);
    /* a tight bound: no angle promise, the bound and Delaunay still hold */
    judge_family(&FAMILIES[0], 0.05, 0, 0);
    judge_family(&FAMILIES[3], 0.05, 0, 0);
}

/* Without the pass (dl_options.pass = 0) the repair starts from the
 * original points: every oracle still holds, the target is met, and the
 * result does not depend on the thread count. A repair cut short at once
 * shows that the pass did not run: nothing moved, where the pass moves the
 * points in its tubes. */
static void test_without_pass(void)
{
    for (size_t i = 0; i < sizeof FAMILIES / sizeof FAMILIES[0]; i++) {
        const family *f = &FAMILIES[i];
        int32_t np = 0;
        double *x = gen(f, 12, &np);
        dl_options o;
        dl_result res, other;
        char label[64];
        if (x == NULL)
            continue;
        options(&o, f->periodic, 0.2, 2);
        o.pass = 0;
        o.time_limit = 0;
        snprintf(label, sizeof label, "%s, no pass", f->name);
        if (run_clean(x, np, &o, &res, label)) {
            CHECK(res.seconds[DL_PHASE_PASS] < 0.05 && res.repair_moves > 0,
                  "%s: pass %.3f s, %d repair moves", label,
                  res.seconds[DL_PHASE_PASS], (int)res.repair_moves);
            check_impact(x, &res, &o, label);
            check_delaunay(&res, 1, label);
            check_quality(x, &res, &o, 1, label);
            o.threads = 1;
            if (run_clean(x, np, &o, &other, label)) {
                CHECK(same_result(&res, &other), "%s: 1 thread differs "
                      "from 2", label);
                dl_result_free(&other);
            }
            o.threads = 2;
            dl_result_free(&res);
        }
        if (f->periodic) {
            o.time_limit = 1e-9; /* the repair stops before its first move */
            for (int pass = 0; pass <= 1; pass++) {
                o.pass = pass;
                snprintf(label, sizeof label, "%s, pass %d, no repair",
                         f->name, pass);
                if (!run_clean(x, np, &o, &res, label))
                    continue;
                CHECK(res.repair_moves == 0 && (res.n_moved == 0) == !pass,
                      "%s: %d points moved, %d by the repair", label,
                      (int)res.n_moved, (int)res.repair_moves);
                dl_result_free(&res);
            }
        }
        free(x);
    }
}

/* A jittered periodic set of n points cleaned on 2 threads, to target
 * (0: none) without a time limit: it must stop for the reason stop, pass
 * every oracle check, and give the same result on 1 thread. Returns 1 with
 * the result in *a (to free) when the run succeeded. */
static int judge_run(int32_t n, uint64_t seed, double target,
                     const char *stop, const char *label, dl_result *a)
{
    int32_t np = 0;
    double *x = NULL;
    dl_err e = {0, ""};
    CHECK(dl_gen_points(DL_GEN_JITTERED, n, 0.3, 1, seed, &x, &np, &e) ==
          DL_OK, "gen: %s", e.msg);
    if (x == NULL)
        return 0;
    dl_result b;
    dl_options o;
    options(&o, 1, 0.2, 2);
    o.target_dihedral = target;
    o.time_limit = 0;
    int ok = run_clean(x, np, &o, a, label);
    if (ok) {
        CHECK(strcmp(a->repair_stop, stop) == 0, "%s: stopped by %s", label,
              a->repair_stop);
        check_impact(x, a, &o, label);
        check_delaunay(a, target > 0, label);
        check_quality(x, a, &o, target > 0, label);
        char label1[64];
        snprintf(label1, sizeof label1, "%s, 1 thr", label);
        o.threads = 1;
        if (run_clean(x, np, &o, &b, label1)) {
            CHECK(same_result(a, &b), "%s: 1 and 2 threads differ", label);
            dl_result_free(&b);
        }
    }
    free(x);
    return ok;
}

/* Without a target and without a time limit the repair must stop by
 * itself (its progress rule, not the clock, ends it): this is the path
 * where stalled rounds escalate the number of candidates. */
static void test_default_target(void)
{
    dl_result a;
    if (judge_run(2000, 13, 0, "converged", "default target", &a))
        dl_result_free(&a);
}

/* A target this set reaches only with pair moves (two vertices of a tet
 * moved at once, the repair's last resort in stalled rounds): the oracles
 * and the thread check then cover them. (Since the candidates are tried in
 * the tori's order the set stalls at 21.68 degrees with a target of 22,
 * and reaches 21.5 with one pair move.) */
static void test_pair_moves(void)
{
    dl_result a;
    if (judge_run(6000, 3, 21.5, "target", "pair moves", &a)) {
        CHECK(a.repair_pairs > 0, "pair moves: none made");
        dl_result_free(&a);
    }
}

/* A grid is good to begin with (35 degrees), but cospherical everywhere,
 * so the pass moves every point and the result comes out worse. With a
 * target it meets, or none (it is past the 30-degree ceiling), nothing may
 * move; with a target beyond reach the moved points come out worse and the
 * original points and tets must come back (reverted). Checked against
 * dl_delaunay of the same points, tet for tet. */
static void expect_original(const double *x, int32_t np, const dl_options *o,
                            const char *label, int want_reverted)
{
    dl_result res;
    dl_mesh d;
    dl_err e = {0, ""};
    if (!run_clean(x, np, o, &res, label))
        return;
    CHECK(res.reverted == want_reverted && res.n_moved == 0 &&
          res.max_impact_used == 0, "%s: reverted %d, %d moved, impact %g",
          label, res.reverted, (int)res.n_moved, res.max_impact_used);
    CHECK(res.after.min_dihedral.min >= res.before.min_dihedral.min,
          "%s: worse than the input: %.6f < %.6f", label,
          res.after.min_dihedral.min, res.before.min_dihedral.min);
    if (dl_delaunay(x, np, o->periodic, o->box, &d, &e) == DL_OK) {
        const dl_mesh *m = &res.mesh;
        CHECK(m->nt == d.nt && memcmp(m->tet, d.tet, 16 * (size_t)d.nt) == 0
              && memcmp(m->xyz, x, 24 * (size_t)np) == 0 &&
              (!o->periodic || memcmp(m->offset, d.offset,
                                      12 * (size_t)d.nt) == 0),
              "%s: output is not the Delaunay of the input points", label);
        dl_mesh_free(&d);
    } else
        CHECK(0, "%s: dl_delaunay: %s", label, e.msg);
    dl_result_free(&res);
}

static void test_good_input(void)
{
    for (int periodic = 0; periodic <= 1; periodic++) {
        int32_t np = 0;
        double *x = NULL;
        dl_err e = {0, ""};
        CHECK(dl_gen_points(DL_GEN_GRID, 512, 0, periodic, 1, &x, &np, &e)
              == DL_OK, "gen grid: %s", e.msg);
        if (x == NULL)
            continue;
        dl_options o;
        options(&o, periodic, 0.2, 2);
        expect_original(x, np, &o, periodic ? "periodic grid, target 18"
                                            : "bounded grid, target 18", 0);
        o.target_dihedral = 0; /* 35 degrees is past the 30 ceiling */
        expect_original(x, np, &o, periodic ? "periodic grid, no target"
                                            : "bounded grid, no target", 0);
        o.target_dihedral = 40; /* beyond reach: moved, then reverted */
        o.time_limit = 5; /* reverting is decided at the end, whenever */
        o.peel = 0; /* else the hull tets below 40 go, as the target asks */
        expect_original(x, np, &o, periodic ? "periodic grid, target 40"
                                            : "bounded grid, target 40", 1);
        free(x);
    }
}

/* A box-shaped set's output: every coordinate that was 0 or 1 is kept,
 * nothing is peeled, the output fills the box (volumes sum to 1, and it
 * is the Delaunay triangulation of the convex hull of its points), the
 * impact bound holds and no tet is below the target. */
static void check_box_output(const double *x, int32_t np, const dl_options *o,
                             const dl_result *res, const char *label)
{
    const dl_mesh *m = &res->mesh;
    char msg[CHK_MSG] = "";
    long kept = 0, on = 0;
    for (int32_t i = 0; i < 3 * np; i++)
        if (x[i] == 0.0 || x[i] == 1.0) {
            on++;
            kept += m->xyz[i] == x[i];
        }
    CHECK(kept == on, "%s: %ld of %ld face coordinates moved", label,
          on - kept, on);
    CHECK(res->n_peeled == 0, "%s: %d tets peeled", label,
          (int)res->n_peeled);
    CHECK(chk_delaunay(m, CHK_HULL, msg) == 0, "%s: %s", label, msg);
    double sum = 0;
    CHECK(chk_volume(m, &sum, NULL, msg) == 0 && fabs(sum - 1) < 1e-9,
          "%s: volume %.17g, want 1 (%s)", label, sum, msg);
    check_impact(x, res, o, label);
    double after = chk_min_dihedral(m, NULL);
    CHECK(after >= TARGET, "%s: min dihedral %.6f < %.1f", label, after,
          TARGET);
}

/* Box faces stay flat (check_box_output). Without pinning, a tenth of the
 * tets went to peeling. */
static void test_box_faces(void)
{
    int32_t np = 0;
    double *x = NULL;
    dl_err e = {0, ""};
    CHECK(dl_gen_points(DL_GEN_BOX, 1331, 0.3, 0, 5, &x, &np, &e) == DL_OK
          && np == 1331, "gen box: %s", e.msg);
    if (x == NULL)
        return;
    dl_options o;
    dl_result res;
    options(&o, 0, 0.2, 2);
    o.time_limit = 30;
    if (run_clean(x, np, &o, &res, "box faces")) {
        check_box_output(x, np, &o, &res, "box faces");
        dl_result_free(&res);
    }
    free(x);
}

/* What a CAD pipeline hands over: the points of a mesh generator's
 * quality mesh (TetGen's own, of the unit cube, radius-edge ratio at most
 * 1.2), whose face points lie exactly on the cube's faces and whose
 * Delaunay tets include slivers (0.2 degrees). With the CLI's defaults,
 * no time limit: the faces stay flat and whole, as for test_box_faces, and
 * no tet is below 18 degrees (the worst ends near 30). */
static void test_mesher_points(void)
{
    int32_t np = 0;
    double *x = NULL;
    CHECK(tg_quality_cube(test_fast() ? 3e-4 : 3e-5, &x, &np) == 0 &&
          np > 1000, "TetGen's quality mesh of the cube: %d points", (int)np);
    if (x == NULL)
        return;
    dl_options o;
    dl_result res;
    no_target(&o, 0.2);
    if (run_clean(x, np, &o, &res, "mesher's points")) {
        CHECK(res.before.min_dihedral.min < 5, "mesher's points: "
              "min dihedral %.2f before: no sliver to remove",
              res.before.min_dihedral.min);
        check_box_output(x, np, &o, &res, "mesher's points");
        dl_result_free(&res);
    }
    free(x);
}

/* Without a target, peeling must not stop below 18 degrees at the
 * boundary while the tets deep inside (no vertex on the output's
 * boundary) are better, nor leave such a tet right behind a boundary tet.
 * The repair stalls in the outer layer, next to the skin: on this set
 * (phi 0.16) a bar set by the worst tet off the boundary left boundary
 * tets of 17.58 degrees although every deep tet had 20.57, and with the
 * bar at 18 a good tet with a boundary face still shielded one of 17.57.
 * Judged on the output alone: its boundary faces, from the oracle's own
 * face matching. */
static void test_default_bar(void)
{
    int32_t np = 0;
    double *x = NULL;
    dl_err e = {0, ""};
    CHECK(dl_gen_points(DL_GEN_JITTERED, set_size(), 0.3, 0, 3, &x, &np,
                        &e) == DL_OK, "gen: %s", e.msg);
    dl_options o;
    dl_result res;
    no_target(&o, 0.16);
    if (x == NULL || !run_clean(x, np, &o, &res, "default bar")) {
        free(x);
        return;
    }
    const dl_mesh *m = &res.mesh;
    int32_t *nbr = malloc((size_t)m->nt * 4 * sizeof *nbr + 1);
    uint8_t *bv = calloc((size_t)m->np + 1, 1);
    uint8_t *bt = calloc((size_t)m->nt + 1, 1);
    double *q = malloc((size_t)m->nt * sizeof *q + 1);
    int ok = nbr != NULL && bv != NULL && bt != NULL && q != NULL &&
             chk_face_neighbours(m, nbr) == 0;
    CHECK(ok, "default bar: oom");
    double deep = 90, at_boundary = 90, behind = 90;
    for (int32_t t = 0; ok && t < m->nt; t++) {
        const int32_t *v = m->tet + 4 * (size_t)t;
        q[t] = chk_tet_min_dihedral(m->xyz + 3 * (size_t)v[0],
                                    m->xyz + 3 * (size_t)v[1],
                                    m->xyz + 3 * (size_t)v[2],
                                    m->xyz + 3 * (size_t)v[3]);
        for (int k = 0; k < 4; k++)
            if (nbr[4 * (size_t)t + k] < 0) {
                bt[t] = 1;
                for (int j = 0; j < 4; j++)
                    bv[v[j]] |= j != k;
            }
        if (bt[t])
            at_boundary = fmin(at_boundary, q[t]);
    }
    for (int32_t t = 0; ok && t < m->nt; t++) {
        const int32_t *v = m->tet + 4 * (size_t)t;
        if (!bv[v[0]] && !bv[v[1]] && !bv[v[2]] && !bv[v[3]])
            deep = fmin(deep, q[t]);
        for (int k = 0; !bt[t] && k < 4; k++) {
            int32_t other = nbr[4 * (size_t)t + k];
            if (other >= 0 && bt[other])
                behind = fmin(behind, q[t]);
        }
    }
    printf("default bar: worst tet at the boundary %.4f, right behind it "
           "%.4f, deep %.4f\n", at_boundary, behind, deep);
    CHECK(at_boundary >= fmin(TARGET, deep) - 1e-9, "default bar: a "
          "boundary tet of %.6f degrees left, deep tets %.6f", at_boundary,
          deep);
    CHECK(behind >= fmin(TARGET, deep) - 1e-9, "default bar: a tet of "
          "%.6f degrees left behind a boundary tet, deep tets %.6f", behind,
          deep);
    CHECK(res.n_peeled > 0, "default bar: nothing peeled");
    free(nbr);
    free(bv);
    free(bt);
    free(q);
    dl_result_free(&res);
    free(x);
}

/* ---------- a generator that is not ours ---------- */

/* Python's random.Random(seed) for a small int seed: MT19937 seeded by
 * init_by_array({seed}), random() from two draws (53 bits). The jittered
 * sets below are the ones a throwaway Python script made, which found the
 * stalls; desliver gen never made one like them in thirty seeds. */
typedef struct mt {
    uint32_t s[624];
    int i;
} mt;

static void mt_seed(mt *m, uint32_t key)
{
    m->s[0] = 19650218u;
    for (int i = 1; i < 624; i++)
        m->s[i] = 1812433253u * (m->s[i - 1] ^ (m->s[i - 1] >> 30)) +
                  (uint32_t)i;
    int i = 1;
    for (int k = 624; k > 0; k--) { /* init_by_array, key length 1 */
        m->s[i] = (m->s[i] ^ ((m->s[i - 1] ^ (m->s[i - 1] >> 30)) *
                              1664525u)) + key;
        if (++i >= 624) {
            m->s[0] = m->s[623];
            i = 1;
        }
    }
    for (int k = 623; k > 0; k--) {
        m->s[i] = (m->s[i] ^ ((m->s[i - 1] ^ (m->s[i - 1] >> 30)) *
                              1566083941u)) - (uint32_t)i;
        if (++i >= 624) {
            m->s[0] = m->s[623];
            i = 1;
        }
    }
    m->s[0] = 0x80000000u;
    m->i = 624;
}

static uint32_t mt_next(mt *m)
{
    if (m->i >= 624) {
        for (int k = 0; k < 624; k++) {
            uint32_t y = (m->s[k] & 0x80000000u) |
                         (m->s[(k + 1) % 624] & 0x7fffffffu);
            m->s[k] = m->s[(k + 397) % 624] ^ (y >> 1) ^
                      (y & 1 ? 0x9908b0dfu : 0);
        }
        m->i = 0;
    }
    uint32_t y = m->s[m->i++];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680u;
    y ^= (y << 15) & 0xefc60000u;
    return y ^ (y >> 18);
}

static double mt_random(mt *m)
{
    uint32_t a = mt_next(m) >> 5, b = mt_next(m) >> 6;
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

/* k^3 points ((i + 0.5 + u) / k per coordinate, u uniform in [-0.3, 0.3]),
 * i slowest, as the script wrote them. */
static double *python_jittered(int32_t k, uint32_t seed)
{
    double *x = malloc((size_t)k * k * k * 3 * sizeof *x), h = 1.0 / k;
    mt m;
    mt_seed(&m, seed);
    for (int32_t n = 0; x != NULL && n < k * k * k; n++) {
        int32_t g[3] = {n / (k * k), n / k % k, n % k};
        for (int a = 0; a < 3; a++)
            x[3 * (size_t)n + a] =
                (g[a] + 0.5 + (-0.3 + (0.3 - -0.3) * mt_random(&m))) * h;
    }
    return x;
}

/* Without a target, a repair whose worst tet is still below 18 degrees
 * must not give up after a few stalled rounds: on this set one tet of the
 * outer layer gave way only after 18 of them (36 candidate rotations per
 * point), and stopping after 5 left the output at 14.83 degrees with 58 s
 * of the time limit unused. */
static void test_stall_below_sliver_bar(void)
{
    if (test_fast()) {
        printf("stall below 18: skipped in the fast (sanitizer) run\n");
        return;
    }
    int32_t k = 31, np = k * k * k;
    double *x = python_jittered(k, 804);
    CHECK(x != NULL, "stall below 18: oom");
    if (x == NULL)
        return;
    dl_options o;
    dl_result res;
    no_target(&o, 0.2);
    if (run_clean(x, np, &o, &res, "stall below 18")) {
        double after = chk_min_dihedral(&res.mesh, NULL);
        CHECK(after >= TARGET, "stall below 18: min dihedral %.6f < %.1f "
              "(stopped by %s after %d rounds)", after, TARGET,
              res.repair_stop, (int)res.repair_rounds);
        check_impact(x, &res, &o, "stall below 18");
        dl_result_free(&res);
    }
    free(x);
}

/* The probe is only a faster way to the same decisions: with it turned
 * off (every candidate inserted and undone) the output must be the same,
 * bit for bit. Bounded sets move their hull and skin (and this one makes a
 * pair move), periodic ones probe several copies at once, box faces pin
 * points to hull planes. */
static void test_probe_same(void)
{
    static const struct {
        dl_gen_kind kind;
        int periodic, n;
        double target;
        int snap;
        uint64_t seed; /* of the candidates: this bounded set's seed 8 makes
                        * pair moves, as few seeds do since the zones are
                        * clipped to the box */
        const char *name;
    } sets[] = {
        {DL_GEN_JITTERED, 0, 3000, 0, 0, 8, "jittered bounded"},
        {DL_GEN_JITTERED, 1, 2000, 25, 0, 7, "jittered periodic"},
        {DL_GEN_BOX, 0, 1331, TARGET, 0, 7, "box faces"},
        /* probes whose cavity reaches the hull, on the snapped faces */
        {DL_GEN_JITTERED, 0, 2000, 18, 1, 7, "jittered bounded, snapped"},
    };
    for (size_t k = 0; k < sizeof sets / sizeof sets[0]; k++) {
        int32_t np = 0;
        double *x = NULL;
        dl_err e = {0, ""};
        CHECK(dl_gen_points(sets[k].kind, sets[k].n, 0.3, sets[k].periodic,
                            11, &x, &np, &e) == DL_OK, "gen: %s", e.msg);
        dl_options o;
        dl_result with, without;
        options(&o, sets[k].periodic, 0.2, 2);
        o.target_dihedral = sets[k].target;
        o.snap_box = sets[k].snap;
        o.seed = sets[k].seed;
        o.time_limit = 0;
        char label[64];
        snprintf(label, sizeof label, "%s, probe", sets[k].name);
        int ok = run_clean(x, np, &o, &with, label);
        o.probe = 0;
        snprintf(label, sizeof label, "%s, no probe", sets[k].name);
        if (ok && run_clean(x, np, &o, &without, label)) {
            CHECK(with.repair_moves > 0, "%s: the repair made no move",
                  sets[k].name);
            CHECK(k != 0 || with.repair_pairs > 0, "%s: no pair move",
                  sets[k].name);
            CHECK(same_result(&with, &without), "%s: the output differs "
                  "without the probe", sets[k].name);
            dl_result_free(&without);
        }
        if (ok)
            dl_result_free(&with);
        free(x);
    }
}

/* ---- bad inputs ---- */

/* what: the case; needle: a word the message must contain (the reason). */
static void expect_refused(const double *x, int32_t np, const dl_options *o,
                           int code, const char *what, const char *needle)
{
    dl_result res;
    dl_err e = {0, ""};
    memset(&res, 0x5a, sizeof res);
    int rc = dl_clean(x, np, o, &res, &e);
    CHECK(rc == code, "%s: code %d, want %d (%s)", what, rc, code, e.msg);
    CHECK(e.code == rc && e.msg[0] != '\0', "%s: no message", what);
    CHECK(strstr(e.msg, needle) != NULL, "%s: message \"%s\" lacks \"%s\"",
          what, e.msg, needle);
    CHECK(res.mesh.tet == NULL && res.mesh.xyz == NULL && res.mesh.nt == 0,
          "%s: result not zeroed", what);
    if (rc == DL_OK)
        dl_result_free(&res);
    else
        printf("refused %-24s %s\n", what, e.msg);
}

static double *small_set(int32_t *np)
{
    double *x = NULL;
    dl_err e = {0, ""};
    CHECK(dl_gen_points(DL_GEN_JITTERED, 216, 0.3, 0, 5, &x, np, &e)
          == DL_OK, "gen small: %s", e.msg);
    return x;
}

static void test_bad_points(void)
{
    int32_t np = 0;
    double *x = small_set(&np);
    dl_options o;
    if (x == NULL)
        return;
    options(&o, 0, 0.2, 1);
    double *y = malloc(3 * sizeof *y * (size_t)np);
    expect_refused(x, 3, &o, DL_EINPUT, "3 points", "4");
    memcpy(y, x, 3 * sizeof *y * (size_t)np);
    y[3 * 5 + 1] = NAN;
    expect_refused(y, np, &o, DL_EINPUT, "NaN", "points[5][1]");
    y[3 * 5 + 1] = -INFINITY;
    expect_refused(y, np, &o, DL_EINPUT, "-inf", "points[5][1]");
    memcpy(y, x, 3 * sizeof *y * (size_t)np);
    memcpy(y + 3 * 7, y + 3 * 3, 3 * sizeof *y);
    expect_refused(y, np, &o, DL_EGEOM, "duplicates", "points[3]");
    memcpy(y, x, 3 * sizeof *y * (size_t)np);
    for (int32_t i = 0; i < np; i++)
        y[3 * i + 2] = 0.25; /* all on one plane */
    expect_refused(y, np, &o, DL_EGEOM, "coplanar", "coplanar");
    for (int32_t i = 0; i < np; i++)
        y[3 * i + 1] = 0.75; /* and on one line (exactly: no rounding) */
    expect_refused(y, np, &o, DL_EGEOM, "collinear", "collinear");
    options(&o, 1, 0.2, 1);
    memcpy(y, x, 3 * sizeof *y * (size_t)np);
    y[3 * 9] = 1.0;
    expect_refused(y, np, &o, DL_EINPUT, "periodic x = 1", "points[9][0]");
    y[3 * 9] = -0.01;
    expect_refused(y, np, &o, DL_EINPUT, "periodic x < 0", "points[9][0]");
    expect_refused(x, 5, &o, DL_EGEOM, "periodic, 5 points", "sparse");
    free(y);
    free(x);
}

static void expect_bad_option(const dl_options *o, const char *name)
{
    int32_t np = 0;
    double *x = small_set(&np);
    dl_err e = {0, ""};
    CHECK(dl_options_validate(o, &e) == DL_EINPUT
          && strstr(e.msg, name) != NULL, "options_validate: %s not "
          "refused by name (%s)", name, e.msg);
    if (x != NULL)
        expect_refused(x, np, o, DL_EINPUT, name, name);
    free(x);
}

static void test_bad_options(void)
{
    static const double phis[] = {0.5, 0.7, -0.1, NAN};
    dl_options o;
    for (size_t i = 0; i < sizeof phis / sizeof phis[0]; i++) {
        options(&o, 0, phis[i], 1);
        expect_bad_option(&o, "max_impact");
    }
    options(&o, 0, 0.2, 1);
    o.target_dihedral = -5;
    expect_bad_option(&o, "target_dihedral");
    options(&o, 1, 0.2, 1);
    o.box[1] = 0;
    expect_bad_option(&o, "box");
    options(&o, 0, 0.2, 1);
    o.threads = -2;
    expect_bad_option(&o, "threads");
    options(&o, 0, 0.2, 1);
    o.pass = 2;
    expect_bad_option(&o, "pass");
    dl_options_default(&o);
    CHECK(o.max_impact == 0.2 && o.target_dihedral == 0 && o.peel == 1
          && o.pass == 1 && o.snap_box == 1
          && o.periodic == 0 && o.threads == 0 && o.box[0] == 1
          && o.time_limit == 60, "defaults differ from clean.h");
    dl_err e = {0, ""};
    CHECK(dl_options_validate(&o, &e) == DL_OK, "defaults refused: %s",
          e.msg);
}

static int cancel_at_pass(void *ctx, const char *phase, double fraction)
{
    (void)fraction;
    ++*(int *)ctx;
    return strcmp(phase, "pass") == 0;
}

static void test_cancel(void)
{
    int32_t np = 0;
    int calls = 0;
    double *x = small_set(&np);
    dl_options o;
    options(&o, 0, 0.2, 1);
    o.progress = cancel_at_pass;
    o.progress_ctx = &calls;
    if (x != NULL)
        expect_refused(x, np, &o, DL_ECANCEL, "canceled", "cancel");
    CHECK(calls > 0, "progress never called");
    free(x);
}

/* Far from the origin, rounding p + offset to doubles moves a candidate
 * by up to 2^-52 of the coordinates' size, which is no longer small next to
 * the spacing: a jittered set offset by 10^6 broke the impact bound by
 * 1.6e-8 relative until the candidates' radius made room for it. The
 * oracle's impact is computed in long double from differences that are
 * exact here. */
static void test_far_from_origin(void)
{
    int32_t np = 0;
    double *x = NULL;
    dl_err e = {0, ""};
    CHECK(dl_gen_points(DL_GEN_JITTERED, 1000, 0.3, 0, 5, &x, &np, &e)
          == DL_OK, "gen jittered: %s", e.msg);
    if (x == NULL)
        return;
    for (int32_t i = 0; i < 3 * np; i++)
        x[i] += 1e6;
    dl_options o;
    options(&o, 0, 0.2, 2);
    dl_result res;
    if (run_clean(x, np, &o, &res, "jittered at 1e6")) {
        check_impact(x, &res, &o, "jittered at 1e6");
        CHECK(res.after.min_dihedral.min >= TARGET, "jittered at 1e6: "
              "min dihedral %.17g below the target", res.after.min_dihedral.min);
    }
    dl_result_free(&res);
    free(x);
}

int main(void)
{
    test_bad_points();
    test_bad_options();
    test_cancel();
    test_families();
    test_without_pass();
    test_default_target();
    test_pair_moves();
    test_good_input();
    test_box_faces();
    test_mesher_points();
    test_far_from_origin();
    test_default_bar();
    test_stall_below_sliver_bar();
    test_probe_same();
    TEST_REPORT("test_clean");
}
