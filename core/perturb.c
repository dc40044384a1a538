/* perturb.c: the paper's pass (Section 5) and the neighbour graph it needs.
 * For p, the forbidden regions are tubes around the circumcircles of the
 * triangles qrs that could form a tetrahedron with p: the link triangles of
 * p's star and the faces of the tets just outside it (a 2-3 flip brings
 * those into the link when p moves). By the Torus Lemma a sliver pqrs has p
 * close to the circle of qrs, so a p' outside every tube cannot close a
 * sliver with those triangles. Following the proof of Sliver Theorem II, only
 * triangles whose three vertices are already placed count: the tets whose
 * last vertex is placed later are that vertex's concern. Points are placed
 * colour class by colour class (no two points of a class within two edges of
 * each other), so a class can be placed in parallel and the result does not
 * depend on the thread count. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "engine_internal.h"
#include "torus.h"

#define MAX_STAR 512
#define MAX_TRI 2048

void dl_engine_vertex_pos(const dl_engine *e, const double *pos, int32_t v,
                          double out[3])
{
    const dl_space *s = &e->sp;
    int32_t o = s->orig[v];
    for (int j = 0; j < 3; j++)
        out[j] = pos[3 * (size_t)o + j] + s->off[3 * (size_t)v + j] * s->box[j];
}

/* N(p) over the slots [lo, hi) into nn (n entries, INFINITY at first). */
static void nn_scan(const dl_engine *e, int32_t lo, int32_t hi, double *nn)
{
    const dl_tri *t = e->sp.tri;
    const int32_t *tv = dl_tri_tets(t);
    const double *x = dl_tri_xyz(t);
    for (int32_t s = lo; s < hi; s++) {
        const int32_t *v = tv + 4 * (size_t)s;
        if (v[0] == DL_DEAD)
            continue;
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) {
                if (v[a] < 0 || v[b] < 0)
                    continue;
                const double *p = x + 3 * (size_t)v[a],
                             *q = x + 3 * (size_t)v[b];
                double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) +
                                (p[1] - q[1]) * (p[1] - q[1]) +
                                (p[2] - q[2]) * (p[2] - q[2]));
                int32_t i = e->sp.orig[v[a]], j = e->sp.orig[v[b]];
                if (d < nn[i]) nn[i] = d;
                if (d < nn[j]) nn[j] = d;
            }
    }
}

typedef struct nn_job {
    const dl_engine *e;
    double *part[2]; /* the engine's nn, and the second thread's */
} nn_job;

static void nn_task(void *arg, int32_t k)
{
    nn_job *j = arg;
    int32_t lo, hi;
    dl_half(dl_tri_nslots(j->e->sp.tri), k, &lo, &hi);
    nn_scan(j->e, lo, hi, j->part[k]);
}

void dl_engine_nn(dl_engine *e)
{
    for (int32_t i = 0; i < e->n; i++)
        e->nn[i] = INFINITY;
    /* two halves of the slots, each with its own minima: a min is the same
     * whatever order it is taken in */
    nn_job j = {e, {e->nn, NULL}};
    if (e->threads >= 2)
        j.part[1] = malloc((size_t)e->n * sizeof *j.part[1]);
    if (j.part[1] == NULL) {
        nn_scan(e, 0, dl_tri_nslots(e->sp.tri), e->nn);
        return;
    }
    for (int32_t i = 0; i < e->n; i++)
        j.part[1][i] = INFINITY;
    dl_parallel_halves(e->threads, nn_task, &j);
    for (int32_t i = 0; i < e->n; i++)
        if (j.part[1][i] < e->nn[i])
            e->nn[i] = j.part[1][i];
    free(j.part[1]);
}

/* ---------- the tets around each point ---------- */

/* The pass reads the star of every point twice (for the graph and for the
 * tori) and moves no tet meanwhile, so the stars are listed once, slot by
 * slot, instead of flooded one by one: the flood was memory bound at 1M
 * points. tet[start[p] .. start[p + 1]) are the live slots holding vertex
 * p, ascending, for the n original points. */
struct dl_stars {
    int32_t *start;  /* n + 1 */
    int32_t *tet;
};

/* Half k of the slots: counts the slots of each point into at[k], or with
 * fill writes them where at[k] says and moves it on. */
typedef struct stars_job {
    const dl_engine *e;
    int32_t *at[2];
    int32_t *tet;
    int fill;
} stars_job;

static void stars_task(void *arg, int32_t k)
{
    stars_job *j = arg;
    const int32_t *tv = dl_tri_tets(j->e->sp.tri);
    int32_t n = j->e->n, lo, hi, *at = j->at[k];
    dl_half(dl_tri_nslots(j->e->sp.tri), k, &lo, &hi);
    for (int32_t s = lo; s < hi; s++)
        if (tv[4 * (size_t)s] != DL_DEAD)
            for (int i = 0; i < 4; i++) {
                int32_t v = tv[4 * (size_t)s + i];
                if (v < 0 || v >= n)
                    continue;
                if (j->fill)
                    j->tet[at[v]++] = s;
                else
                    at[v]++;
            }
}

/* The two halves of the slots are counted and filled in parallel, the
 * first half's slots of each point before the second's: ascending, as one
 * scan would list them. */
static int stars_build(const dl_engine *e, dl_stars *st)
{
    int32_t n = e->n;
    stars_job j = {e, {calloc((size_t)n + 1, sizeof(int32_t)),
                       calloc((size_t)n + 1, sizeof(int32_t))}, NULL, 0};
    int32_t *start = malloc(((size_t)n + 1) * sizeof *start);
    int rc = DL_ENOMEM;
    if (j.at[0] == NULL || j.at[1] == NULL || start == NULL)
        goto done;
    dl_parallel_halves(e->threads, stars_task, &j);
    start[0] = 0;
    for (int32_t p = 0; p < n; p++) {
        int32_t a = j.at[0][p], b = j.at[1][p];
        j.at[0][p] = start[p];
        j.at[1][p] = start[p] + a;
        start[p + 1] = start[p] + a + b;
    }
    j.tet = dl_big_realloc(NULL, (size_t)start[n] * sizeof *j.tet + 1);
    if (j.tet == NULL)
        goto done;
    j.fill = 1;
    dl_parallel_halves(e->threads, stars_task, &j);
    st->start = start;
    st->tet = j.tet;
    start = NULL;
    rc = DL_OK;
done:
    free(j.at[0]);
    free(j.at[1]);
    free(start);
    return rc;
}

static const int32_t *star_of(const dl_stars *st, int32_t p, int *ns)
{
    *ns = st->start[p + 1] - st->start[p];
    return st->tet + st->start[p];
}

/* ---------- neighbour graph and colouring ---------- */

typedef struct graph {
    int32_t *start;  /* n+1 */
    int32_t *adj;
} graph;

typedef struct graph_ctx {
    const dl_engine *e;
    const dl_stars *st;
    graph *g;
    int32_t *tmp;    /* n * SLOT first neighbours */
    int fill;        /* 0: find neighbours, 1: write the overflowing ones */
    int failed;      /* a star too large: set atomically by any thread */
} graph_ctx;

/* A set of point indices: open addressing with linear probing, -1 empty,
 * kept at most half full. Membership used to be a scan of the neighbours
 * found so far, three quarters of the graph's instructions. */
typedef struct idset {
    int32_t *slot;
    uint32_t mask;
    int shift;       /* 32 - log2(mask + 1): the hash's top bits index */
} idset;

/* Adds o; returns 1 when it was not there yet. */
static int idset_add(idset *s, int32_t o)
{
    uint32_t h = ((uint32_t)o * 0x9E3779B1u) >> s->shift;
    while (s->slot[h] != -1) {
        if (s->slot[h] == o)
            return 0;
        h = (h + 1) & s->mask;
    }
    s->slot[h] = o;
    return 1;
}

/* Original-point neighbours of original p (through p's own star, which
 * already reaches every neighbour, copies included), in the order first
 * met. Writes at most cap; returns the count, or -1 when out of memory. */
static int neighbours(const dl_engine *e, const dl_stars *st, int32_t p,
                      int32_t *out, int cap)
{
    enum { SET = 1024 };
    int32_t setbuf[SET];
    int ns;
    const int32_t *star = star_of(st, p, &ns);
    idset seen = {setbuf, 15, 28};
    while (seen.mask + 1 < 8 * (uint32_t)ns) {
        seen.mask = 2 * seen.mask + 1;  /* 4 ns values at most */
        seen.shift--;
    }
    if (seen.mask >= SET)
        seen.slot = malloc((seen.mask + 1) * sizeof *seen.slot);
    if (seen.slot == NULL)
        return -1;
    memset(seen.slot, 0xff, (seen.mask + 1) * sizeof *seen.slot);
    const int32_t *tv = dl_tri_tets(e->sp.tri);
    int n = 0;
    for (int k = 0; k < ns && n <= cap; k++)
        for (int i = 0; i < 4; i++) {
            int32_t v = tv[4 * (size_t)star[k] + i];
            if (v < 0)
                continue;
            int32_t o = e->sp.orig[v];
            if (o != p && idset_add(&seen, o) && n++ < cap)
                out[n - 1] = o;
        }
    if (seen.slot != setbuf)
        free(seen.slot);
    return n <= cap ? n : -1 - cap; /* more than cap: a failure */
}

/* Neighbours are found once: the first SLOT go into a fixed slice per point,
 * and only points with more (rare in well-spaced sets) are recomputed when
 * the adjacency is written. */
enum { SLOT = 32 };

static void graph_task(void *arg, int32_t p)
{
    graph_ctx *c = arg;
    enum { CAP = 4 * MAX_STAR };
    int32_t buf[CAP];
    if (c->fill && c->g->start[p + 1] - c->g->start[p] <= SLOT)
        return; /* copied from the slice already */
    int n = neighbours(c->e, c->st, p, buf, CAP);
    if (n < 0) {
        __atomic_store_n(&c->failed, 1, __ATOMIC_RELAXED);
        n = 0;
    }
    if (!c->fill) {
        memcpy(c->tmp + (size_t)p * SLOT, buf,
               (size_t)(n < SLOT ? n : SLOT) * sizeof *buf);
        c->g->start[p + 1] = n;
        return;
    }
    memcpy(c->g->adj + c->g->start[p], buf, (size_t)n * sizeof *buf);
}

static int build_graph(const dl_engine *e, const dl_stars *st, graph *g)
{
    g->start = calloc((size_t)e->n + 1, sizeof *g->start);
    int32_t *tmp = dl_big_realloc(NULL, (size_t)e->n * SLOT * sizeof *tmp + 1);
    if (g->start == NULL || tmp == NULL) {
        free(tmp);
        return DL_ENOMEM;
    }
    graph_ctx c = {e, st, g, tmp, 0, 0};
    dl_parallel_for(e->threads, e->n, graph_task, &c);
    for (int32_t i = 0; i < e->n; i++)
        g->start[i + 1] += g->start[i];
    g->adj = malloc((size_t)(g->start[e->n] + 1) * sizeof *g->adj);
    if (g->adj == NULL || c.failed) {
        free(tmp);
        return DL_ENOMEM;
    }
    for (int32_t i = 0; i < e->n; i++) {
        int32_t d = g->start[i + 1] - g->start[i];
        if (d <= SLOT)
            memcpy(g->adj + g->start[i], tmp + (size_t)i * SLOT,
                   (size_t)d * sizeof *tmp);
    }
    free(tmp);
    c.fill = 1;
    dl_parallel_for(e->threads, e->n, graph_task, &c);
    return c.failed ? DL_ENOMEM : DL_OK;
}

/* Greedy colouring in index order of the graph "within two edges". The
 * points not coloured yet (index p and up) hold colour MAXC, whose stamp
 * nobody reads: marking every neighbour without asking which are below p
 * took the colouring from 1.0 to 0.34 s at 1M points (the test was a
 * coin-flip branch, 225 times a point). */
static int colour_points(const dl_engine *e, const graph *g, int32_t *col,
                         int32_t *ncol)
{
    enum { MAXC = 4096 };
    uint32_t *used = calloc(MAXC + 1, sizeof *used);
    if (used == NULL)
        return DL_ENOMEM;
    for (int32_t p = 0; p < e->n; p++)
        col[p] = MAXC;
    int32_t nc = 0;
    for (int32_t p = 0; p < e->n; p++) {
        uint32_t stamp = (uint32_t)p + 1;
        for (int32_t a = g->start[p]; a < g->start[p + 1]; a++) {
            int32_t q = g->adj[a];
            used[col[q]] = stamp;
            for (int32_t b = g->start[q]; b < g->start[q + 1]; b++)
                used[col[g->adj[b]]] = stamp;
        }
        int32_t c = 0;
        while (c < MAXC - 1 && used[c] == stamp)
            c++;
        col[p] = c;
        if (c + 1 > nc)
            nc = c + 1;
    }
    free(used);
    *ncol = nc;
    return DL_OK;
}

/* ---------- placing one point ---------- */

typedef struct pass_ctx {
    dl_engine *e;
    const dl_stars *st;
    const int32_t *col;
    const int32_t *members;
    int32_t nmembers, colour;
    double cand[DL_NCAND][3];
} pass_ctx;

static int placed(const pass_ctx *c, int32_t v)
{
    return v >= 0 && c->col[c->e->sp.orig[v]] < c->colour;
}

/* Vertex v as a corner of a triangle around p: usable when placed and not
 * a copy of p, and then its position is written to x. */
static int corner(const pass_ctx *c, int32_t p, int32_t v, double x[3])
{
    if (!placed(c, v) || c->e->sp.orig[v] == p)
        return 0;
    dl_engine_vertex_pos(c->e, c->e->cur, v, x);
    return 1;
}

static int add_triangle(const double *A, const double *B, const double *D,
                        const double *pp, double reach, dl_circle *out)
{
    return dl_circle_of(A, B, D, out) && dl_circle_reaches(out, pp, reach);
}

/* The triangles around p whose tubes meet p's impact ball. For each star
 * tet: its link triangle, then the three faces of the tet across it that
 * do not lie on the link. Each corner's position is found once per tet,
 * not once per triangle. */
static int gather_tori(const pass_ctx *c, int32_t p, double reach,
                       dl_circle *tri)
{
    const dl_tri *t = c->e->sp.tri;
    const int32_t *tv = dl_tri_tets(t), *nb = dl_tri_nbrs(t);
    const double *pp = dl_engine_home(c->e, p);
    int ns, n = 0;
    const int32_t *star = star_of(c->st, p, &ns);
    if (ns > MAX_STAR) /* the first MAX_STAR tets are enough to aim */
        ns = MAX_STAR;
    /* The tets across the link are not the star's, and reading their
     * apexes one by one stalled on memory (58% of this function's time at
     * 1M points): request them all first, so that the misses overlap. */
    int8_t at[MAX_STAR]; /* p's place in each star tet */
    for (int k = 0; k < ns; k++) {
        const int32_t *v = tv + 4 * (size_t)star[k];
        at[k] = (int8_t)(v[0] == p ? 0 : v[1] == p ? 1 : v[2] == p ? 2 : 3);
        __builtin_prefetch(tv + nb[4 * (size_t)star[k] + at[k]]);
    }
    for (int k = 0; k < ns && n + 4 <= MAX_TRI; k++) {
        const int32_t *v = tv + 4 * (size_t)star[k];
        int i = at[k];
        double X[4][3];
        int ok[3];
        for (int j = 0; j < 3; j++)
            ok[j] = corner(c, p, v[DL_FACE[i][j]], X[j]);
        if (ok[0] && ok[1] && ok[2])
            n += add_triangle(X[0], X[1], X[2], pp, reach, &tri[n]);
        int32_t x = tv[nb[4 * (size_t)star[k] + i]];
        if (x < 0 || !corner(c, p, x, X[3]))
            continue;
        for (int j = 0; j < 3; j++)
            if (ok[j] && ok[(j + 1) % 3])
                n += add_triangle(X[j], X[(j + 1) % 3], X[3], pp, reach,
                                  &tri[n]);
    }
    return n;
}

/* A class's points lie far apart, so each star is a fresh set of cache
 * misses, and gathering its tori waited on them (a third of the time
 * placing takes at 1M points). The points some places ahead have their
 * star lists requested, and those nearer their tets and neighbours, so
 * that the misses overlap with this point's work: the 1M pass 3.03-3.08 s
 * -> 2.86-2.87 s. (Their vertices' positions too made it slower.) */
enum { AHEAD_TETS = 8, AHEAD_LIST = 16 };

static void prefetch_ahead(const pass_ctx *c, int32_t k)
{
    if (k + AHEAD_LIST < c->nmembers) {
        int32_t q = c->members[k + AHEAD_LIST];
        __builtin_prefetch(c->st->tet + c->st->start[q]);
    }
    if (k + AHEAD_TETS >= c->nmembers)
        return;
    const int32_t *tv = dl_tri_tets(c->e->sp.tri);
    const int32_t *nb = dl_tri_nbrs(c->e->sp.tri);
    int ns;
    const int32_t *star = star_of(c->st, c->members[k + AHEAD_TETS], &ns);
    for (int j = 0; j < ns && j < MAX_STAR; j++) {
        __builtin_prefetch(tv + 4 * (size_t)star[j]);
        __builtin_prefetch(nb + 4 * (size_t)star[j]);
    }
}

static void place_point(void *arg, int32_t k)
{
    pass_ctx *c = arg;
    dl_engine *e = c->e;
    int32_t p = c->members[k];
    prefetch_ahead(c, k);
    double reach = dl_engine_reach(e, p);
    dl_circle tri[MAX_TRI];
    int nt = gather_tori(c, p, reach, tri);
    const double *pp = dl_engine_home(e, p);
    double rot[9];
    dl_candidate_rotation(e->opt->seed, p, rot);
    double best = -1, bx[3] = {pp[0], pp[1], pp[2]};
    for (int m = 0; m < DL_NCAND; m++) {
        double x[3];
        dl_engine_candidate(e, p, rot, c->cand[m], x);
        if (!dl_engine_admissible(e, x))
            continue;
        int at;
        double score = dl_circles_clearance(tri, nt, x, best, &at);
        if (score <= best && at > 0) {
            /* the tube that ruled x out likely rules out the next
             * candidate, a neighbour: it goes first (a winner meets every
             * tube, so its score is the same bits in any order) */
            dl_circle first = tri[at];
            tri[at] = tri[0];
            tri[0] = first;
        }
        if (score > best) {
            best = score;
            memcpy(bx, x, sizeof bx);
        }
        if (m == 0 && best >= DL_TORUS_TAU)
            break; /* p is clear of every tube: it stays */
    }
    memcpy(e->cur + 3 * (size_t)p, bx, sizeof bx);
}

int dl_pass_colour(const dl_engine *e, const dl_stars *st, int32_t *col,
                   int32_t *ncol)
{
    dl_stars own = {NULL, NULL};
    if (st == NULL && stars_build(e, &own) != DL_OK)
        return DL_ENOMEM;
    graph g = {NULL, NULL};
    int rc = build_graph(e, st != NULL ? st : &own, &g);
    if (rc == DL_OK)
        rc = colour_points(e, &g, col, ncol);
    free(g.start);
    free(g.adj);
    free(own.start);
    free(own.tet);
    return rc;
}

int dl_pass_run(dl_engine *e)
{
    dl_stars st = {NULL, NULL};
    int32_t *col = malloc((size_t)e->n * sizeof *col);
    int32_t *members = malloc((size_t)e->n * sizeof *members);
    int32_t ncol = 0, *cstart = NULL;
    int rc = DL_ENOMEM;
    if (col == NULL || members == NULL || stars_build(e, &st) != DL_OK ||
        dl_pass_colour(e, &st, col, &ncol) != DL_OK)
        goto done;
    cstart = calloc((size_t)ncol + 1, sizeof *cstart);
    if (cstart == NULL)
        goto done;
    for (int32_t i = 0; i < e->n; i++)
        cstart[col[i] + 1]++;
    for (int32_t c = 0; c < ncol; c++)
        cstart[c + 1] += cstart[c];
    for (int32_t i = 0, *fill = cstart; i < e->n; i++)
        members[fill[col[i]]++] = i;
    /* the fill shifted every start by one class: shift back */
    memmove(cstart + 1, cstart, (size_t)ncol * sizeof *cstart);
    cstart[0] = 0;
    pass_ctx c = {e, &st, col, NULL, 0, 0, {{0}}};
    dl_candidates(c.cand);
    for (int32_t k = 0; k < ncol; k++) {
        c.members = members + cstart[k];
        c.nmembers = cstart[k + 1] - cstart[k];
        c.colour = k;
        dl_parallel_for(e->threads, cstart[k + 1] - cstart[k], place_point,
                        &c);
        if (e->opt->progress &&
            e->opt->progress(e->opt->progress_ctx, "pass",
                             (double)(k + 1) / ncol)) {
            rc = DL_ECANCEL;
            goto done;
        }
    }
    rc = DL_OK;
done:
    free(st.start);
    free(st.tet);
    free(col);
    free(members);
    free(cstart);
    return rc;
}
