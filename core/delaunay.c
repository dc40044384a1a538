/* delaunay.c: the dynamic Delaunay triangulation; see delaunay.h.
 * Insertion is Bowyer-Watson from a visibility walk. Removal re-triangulates
 * the star of v from the Delaunay triangulation of its link vertices (the
 * tets of that small triangulation inside the old star, found by flood fill
 * from the star's boundary faces): with symbolic perturbation both are
 * unique, so they agree. Every change of a pre-existing tet goes through
 * tet_kill / nbr_set, which log it while a transaction is open. */
#include "delaunay.h"

#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "order.h"
#include "parallel.h"
#include "predicates.h"

const int DL_FACE[4][3] = {{1, 2, 3}, {0, 3, 2}, {3, 0, 1}, {2, 1, 0}};

#define MAX_TETS ((int32_t)1 << 29)

typedef struct ivec {
    int32_t *a;
    int32_t n, cap;
} ivec;

/* An entry of the tuple table that dl_tri_replace names tets and faces
 * with (a face leaves v[3] to a tag). */
typedef struct tuple {
    int32_t v[4];
    int32_t val;
} tuple;

struct dl_tri {
    int32_t np, cap_p;
    double *xyz;
    int32_t *vtet;          /* a live tet of each vertex, -1 if none */
    int32_t ns, cap_t;      /* tet slots in use, allocated */
    int32_t *tet, *nbr;
    int32_t *spare_tet, *spare_nbr; /* sort_slots writes here */
    int32_t spare_cap;
    uint32_t *mark;         /* per slot, compared with stamp */
    uint32_t *born;         /* per slot: the transaction that created it */
    uint32_t tx_id;         /* current transaction, counted from 1 */
    uint32_t stamp;
    int32_t free_head;      /* dead slots, linked through nbr[4t] */
    int32_t last;           /* walk hint: the last tet created */
    uint32_t rng;           /* deterministic walk randomisation */
    ivec cav, bnd, fresh, star, link, inset;
    ivec pcav, pbnd;        /* the last probe's cavities and their faces */
    int32_t pstart[DL_PROBE_MAX + 1]; /* point k's faces: pbnd[pstart[k]..] */
    uint32_t pguard, pnext; /* stamps of the last probe: [pguard, pnext) */
    struct sphere_slot *sph; /* the probes' circumspheres (probe_conflict) */
    uint32_t sph_epoch;     /* their validity: bumped when a point moves */
    int64_t *ekey;          /* edge hash for gluing new tets */
    int32_t *eval;
    int32_t ecap;
    ivec eused;
    int32_t *bmark;         /* removal: per local face, outer nbr + 1 */
    int32_t bmark_cap;
    int32_t *lkey, *lval;   /* removal: link vertices by id (local_id) */
    uint32_t lmask, lcap;
    dl_tri *local;          /* scratch triangulation of a link */
    tuple *tup;             /* replace: tets or faces by their vertices */
    int32_t tcap;
    ivec rslot, rmatch;     /* replace: slots to kill, faces' partners */
    /* transaction log; a savepoint holds the log's length at some moment */
    int in_tx;
    struct savepoint {
        int32_t created, killed, nlog, pid, ns, free_head;
    } tx_begin, tx_mark;
    ivec tx_created, tx_killed, tx_kdata, tx_nlog, tx_pid;
    double *tx_pxyz;
    int32_t tx_pcap;
    /* Set only in a region's view (see build_round): the region's side of
     * each vertex, which region this is, and how many slots its free list
     * holds. */
    const uint8_t *side;
    uint8_t region;
    int32_t nfree;
};

/* insert_vertex in a region's view: the point must wait for the serial
 * part of its round (a value no DL_E* code takes). */
enum { DEFER = 2 };

/* The circumspheres of the tets the probes test, by slot, direct-mapped:
 * the candidates for one point all probe the tets around the same hole,
 * about twenty times each. An entry holds while its slot holds the same
 * vertices, in the same order, and no point has moved since it was made
 * (a slot can die and come back with the same vertices, one of them
 * elsewhere). */
enum { SPH_BITS = 10 };
typedef struct sphere_slot {
    int32_t slot, v[4];
    uint32_t epoch;
    dl_sphere s;
} sphere_slot;

/* ---------- small helpers ---------- */

/* Some point has new coordinates: every cached circumsphere may be stale. */
static void points_moved(dl_tri *t)
{
    if (++t->sph_epoch == 0) {
        if (t->sph != NULL)
            memset(t->sph, 0, ((size_t)1 << SPH_BITS) * sizeof *t->sph);
        t->sph_epoch = 1; /* entries at 0 are never valid */
    }
}

/* Every change of one point's coordinates goes through here. */
static void set_point(dl_tri *t, int32_t v, const double p[3])
{
    memcpy(t->xyz + 3 * (size_t)v, p, 3 * sizeof(double));
    points_moved(t);
}

/* The first of n fresh stamps (t->stamp + 1 .. + n, none held by a slot
 * yet). Before the counter would wrap, every mark is cleared, so that an old
 * mark is never taken for a new one. */
static uint32_t stamps(dl_tri *t, uint32_t n)
{
    if (t->stamp > UINT32_MAX - n - 1) {
        memset(t->mark, 0, (size_t)t->cap_t * sizeof *t->mark);
        t->stamp = 0;
    }
    t->stamp += n;
    return t->stamp - n + 1;
}

static inline int ivec_push(ivec *v, int32_t x)
{
    if (__builtin_expect(v->n == v->cap, 0)) {
        int32_t cap = v->cap ? 2 * v->cap : 64;
        int32_t *a = realloc(v->a, (size_t)cap * sizeof *a);
        if (a == NULL)
            return DL_ENOMEM;
        v->a = a;
        v->cap = cap;
    }
    v->a[v->n++] = x;
    return DL_OK;
}

/* Room for n elements in v, whatever it holds. */
static int ivec_reserve(ivec *v, int32_t n)
{
    if (n > v->cap) {
        int32_t *a = realloc(v->a, (size_t)n * sizeof *a);
        if (a == NULL)
            return DL_ENOMEM;
        v->a = a;
        v->cap = n;
    }
    return DL_OK;
}

static void ivec_free(ivec *v)
{
    free(v->a);
    v->a = NULL;
    v->n = v->cap = 0;
}

static inline const double *P(const dl_tri *t, int32_t v)
{
    return t->xyz + 3 * (size_t)v;
}

static inline uint32_t next_rng(dl_tri *t)
{
    t->rng = t->rng * 1664525u + 1013904223u;
    return t->rng >> 16;
}

static int oom(dl_err *err)
{
    return dl_err_set(err, DL_ENOMEM, "out of memory in the Delaunay kernel");
}

dl_tri *dl_tri_new(dl_err *err)
{
    dl_tri *t = calloc(1, sizeof *t);
    if (t == NULL) {
        oom(err);
        return NULL;
    }
    t->free_head = -1;
    t->last = -1;
    return t;
}

void dl_tri_drop_spare(dl_tri *t)
{
    free(t->spare_tet);
    free(t->spare_nbr);
    t->spare_tet = t->spare_nbr = NULL;
    t->spare_cap = 0;
}

void dl_tri_free(dl_tri *t)
{
    if (t == NULL)
        return;
    free(t->xyz);
    free(t->vtet);
    free(t->tet);
    free(t->nbr);
    free(t->spare_tet);
    free(t->spare_nbr);
    free(t->mark);
    free(t->born);
    free(t->ekey);
    free(t->eval);
    free(t->bmark);
    free(t->lkey);
    free(t->lval);
    free(t->tx_pxyz);
    free(t->tup);
    free(t->sph);
    ivec *vs[] = {&t->cav, &t->bnd, &t->fresh, &t->star, &t->link,
                  &t->inset, &t->pcav, &t->pbnd, &t->eused, &t->tx_created,
                  &t->tx_killed, &t->tx_kdata, &t->tx_nlog, &t->tx_pid,
                  &t->rslot, &t->rmatch};
    for (size_t i = 0; i < sizeof vs / sizeof vs[0]; i++)
        ivec_free(vs[i]);
    dl_tri_free(t->local);
    free(t);
}

int32_t dl_tri_npoints(const dl_tri *t) { return t->np; }
int32_t dl_tri_nslots(const dl_tri *t) { return t->ns; }
const int32_t *dl_tri_tets(const dl_tri *t) { return t->tet; }
const int32_t *dl_tri_nbrs(const dl_tri *t) { return t->nbr; }
const double *dl_tri_xyz(const dl_tri *t) { return t->xyz; }
int32_t dl_tri_vertex_tet(const dl_tri *t, int32_t v) { return t->vtet[v]; }

/* ---------- tet slots and the log ---------- */

/* The slot arrays resized to hold cap slots, cap > t->cap_t. */
static int resize_tets(dl_tri *t, int64_t cap)
{
    int32_t *tet = dl_big_realloc(t->tet, (size_t)cap * 4 * sizeof *tet);
    if (tet == NULL)
        return DL_ENOMEM;
    t->tet = tet;
    int32_t *nbr = dl_big_realloc(t->nbr, (size_t)cap * 4 * sizeof *nbr);
    if (nbr == NULL)
        return DL_ENOMEM;
    t->nbr = nbr;
    uint32_t *mark = dl_big_realloc(t->mark, (size_t)cap * sizeof *mark);
    if (mark == NULL)
        return DL_ENOMEM;
    memset(mark + t->cap_t, 0, (size_t)(cap - t->cap_t) * sizeof *mark);
    t->mark = mark;
    uint32_t *born = dl_big_realloc(t->born, (size_t)cap * sizeof *born);
    if (born == NULL)
        return DL_ENOMEM;
    memset(born + t->cap_t, 0, (size_t)(cap - t->cap_t) * sizeof *born);
    t->born = born;
    t->cap_t = (int32_t)cap;
    return DL_OK;
}

/* Room for need slots, growing by half at least: insertions ask for one
 * slot more at a time. */
static int grow_tets(dl_tri *t, int32_t need)
{
    if (need <= t->cap_t)
        return DL_OK;
    if (need > MAX_TETS)
        return DL_ERANGE;
    int64_t cap = t->cap_t ? (int64_t)t->cap_t * 3 / 2 : 1024;
    if (cap < need)
        cap = need;
    if (cap > MAX_TETS)
        cap = MAX_TETS;
    return resize_tets(t, cap);
}

/* A build's first reservation, for np points: about 6.5 tets a point, so
 * 7 leaves room. It is an estimate, so arrays within a sixteenth of it
 * stay as they are: a rebuild after the pass may hold a few more periodic
 * copies than the build before it, and resizing its arrays for them (1M
 * Poisson-disk points: 490 slots over 8.3M) cost 0.6 s, a copy of 330 MB
 * into new pages. */
static int reserve_tets(dl_tri *t, int32_t np)
{
    int64_t want = np > 64 ? 7 * (int64_t)np : 512;
    if (t->cap_t >= want - want / 16)
        return DL_OK;
    return want > MAX_TETS ? DL_ERANGE : resize_tets(t, want);
}

/* A fresh slot holding a b c d; neighbours are set by the caller. */
static int tet_new(dl_tri *t, int32_t a, int32_t b, int32_t c, int32_t d,
                   int32_t *out)
{
    int32_t s;
    if (t->free_head >= 0) {
        s = t->free_head;
        t->free_head = t->nbr[4 * s];
    } else {
        int rc = grow_tets(t, t->ns + 1);
        if (rc != DL_OK)
            return rc;
        s = t->ns++;
    }
    int32_t *v = t->tet + 4 * (size_t)s;
    v[0] = a; v[1] = b; v[2] = c; v[3] = d;
    t->mark[s] = 0;
    t->born[s] = t->in_tx ? t->tx_id : 0;
    if (t->in_tx && ivec_push(&t->tx_created, s) != DL_OK)
        return DL_ENOMEM;
    *out = s;
    return DL_OK;
}

static void free_push(dl_tri *t, int32_t s)
{
    t->tet[4 * (size_t)s] = DL_DEAD;
    t->nbr[4 * (size_t)s] = t->free_head;
    t->free_head = s;
}

static int tet_kill(dl_tri *t, int32_t s)
{
    if (!t->in_tx) {
        free_push(t, s);
        return DL_OK;
    }
    if (ivec_push(&t->tx_killed, s) != DL_OK)
        return DL_ENOMEM;
    for (int i = 0; i < 4; i++)
        if (ivec_push(&t->tx_kdata, t->tet[4 * (size_t)s + i]) != DL_OK)
            return DL_ENOMEM;
    for (int i = 0; i < 4; i++)
        if (ivec_push(&t->tx_kdata, t->nbr[4 * (size_t)s + i]) != DL_OK)
            return DL_ENOMEM;
    t->tet[4 * (size_t)s] = DL_DEAD;
    return DL_OK;
}

static int nbr_set(dl_tri *t, int32_t slot, int32_t value)
{
    if (t->in_tx) {
        if (ivec_push(&t->tx_nlog, slot) != DL_OK ||
            ivec_push(&t->tx_nlog, t->nbr[slot]) != DL_OK)
            return DL_ENOMEM;
    }
    t->nbr[slot] = value;
    return DL_OK;
}

static int link2(dl_tri *t, int32_t a, int32_t b)
{
    if (nbr_set(t, a, b) != DL_OK || nbr_set(t, b, a) != DL_OK)
        return DL_ENOMEM;
    return DL_OK;
}

static void save(const dl_tri *t, struct savepoint *sp)
{
    sp->created = t->tx_created.n;
    sp->killed = t->tx_killed.n;
    sp->nlog = t->tx_nlog.n;
    sp->pid = t->tx_pid.n;
    sp->ns = t->ns;
    sp->free_head = t->free_head;
}

void dl_tri_begin(dl_tri *t)
{
    t->in_tx = 1;
    t->tx_id++;
    t->tx_created.n = t->tx_killed.n = t->tx_kdata.n = 0;
    t->tx_nlog.n = t->tx_pid.n = 0;
    save(t, &t->tx_begin);
    t->tx_mark = t->tx_begin;
}

void dl_tri_commit(dl_tri *t)
{
    for (int32_t k = 0; k < t->tx_killed.n; k++)
        free_push(t, t->tx_killed.a[k]);
    t->in_tx = 0;
}

static void set_vtet(dl_tri *t, int32_t s)
{
    for (int i = 0; i < 4; i++) {
        int32_t v = t->tet[4 * (size_t)s + i];
        if (v >= 0)
            t->vtet[v] = s;
    }
}

/* Undoes everything logged after sp. Killed tets come back with their old
 * contents, neighbour writes are reverted newest first, created slots go
 * back to the free list in reverse order (which restores it exactly), and
 * vertices placed after sp are unplaced again. */
static void rollback_to(dl_tri *t, const struct savepoint *sp)
{
    for (int32_t k = sp->killed; k < t->tx_killed.n; k++) {
        int32_t s = t->tx_killed.a[k];
        const int32_t *d = t->tx_kdata.a + 8 * (size_t)k;
        memcpy(t->tet + 4 * (size_t)s, d, 4 * sizeof *d);
        memcpy(t->nbr + 4 * (size_t)s, d + 4, 4 * sizeof *d);
    }
    for (int32_t k = t->tx_nlog.n - 2; k >= sp->nlog; k -= 2)
        t->nbr[t->tx_nlog.a[k]] = t->tx_nlog.a[k + 1];
    for (int32_t k = t->tx_created.n - 1; k >= sp->created; k--) {
        int32_t s = t->tx_created.a[k];
        if (s < sp->ns)
            free_push(t, s);
        else
            t->tet[4 * (size_t)s] = DL_DEAD;
    }
    t->ns = sp->ns;
    t->free_head = sp->free_head;
    for (int32_t k = t->tx_pid.n - 1; k >= sp->pid; k--) {
        int32_t v = t->tx_pid.a[k];
        set_point(t, v, t->tx_pxyz + 3 * k);
        t->vtet[v] = -1;
    }
    for (int32_t k = sp->killed; k < t->tx_killed.n; k++)
        if (t->tet[4 * (size_t)t->tx_killed.a[k]] != DL_DEAD)
            set_vtet(t, t->tx_killed.a[k]); /* not if born after sp */
    int32_t first_restored = t->tx_killed.n > sp->killed
                                 ? t->tx_killed.a[sp->killed] : -1;
    t->tx_created.n = sp->created;
    t->tx_killed.n = sp->killed;
    t->tx_kdata.n = 8 * sp->killed;
    t->tx_nlog.n = sp->nlog;
    t->tx_pid.n = sp->pid;
    if (t->last < 0 || t->last >= t->ns ||
        t->tet[4 * (size_t)t->last] == DL_DEAD)
        t->last = first_restored;
    for (int32_t s = 0; t->last < 0 && s < t->ns; s++)
        if (t->tet[4 * (size_t)s] != DL_DEAD)
            t->last = s; /* only when nothing was killed: rare */
}

void dl_tri_rollback(dl_tri *t)
{
    rollback_to(t, &t->tx_begin);
    t->in_tx = 0;
}

void dl_tri_mark(dl_tri *t)
{
    save(t, &t->tx_mark);
}

void dl_tri_rollback_to_mark(dl_tri *t)
{
    rollback_to(t, &t->tx_mark);
}

int32_t dl_tri_ncreated(const dl_tri *t) { return t->tx_created.n; }
const int32_t *dl_tri_created(const dl_tri *t) { return t->tx_created.a; }
int32_t dl_tri_nkilled(const dl_tri *t) { return t->tx_killed.n; }

int32_t dl_tri_killed_slot(const dl_tri *t, int32_t k)
{
    return t->tx_killed.a[k];
}

const int32_t *dl_tri_killed_tet(const dl_tri *t, int32_t k)
{
    /* a slot created in this transaction was not there before begin */
    if (t->born[t->tx_killed.a[k]] == t->tx_id)
        return NULL;
    return t->tx_kdata.a + 8 * (size_t)k;
}

/* ---------- predicates on tets ---------- */

static inline int inf_pos(const int32_t *v)
{
    for (int i = 0; i < 4; i++)
        if (v[i] == DL_VINF)
            return i;
    return -1;
}

/* Is p inside the circumsphere of the tet with vertices v (for an infinite
 * tet: beyond its hull face, or on its plane inside its circumcircle)? */
static inline int conflicts(const dl_tri *t, const int32_t *v,
                            const double *p)
{
    int k = inf_pos(v);
    if (k < 0)
        return dl_insphere_sos(P(t, v[0]), P(t, v[1]), P(t, v[2]),
                               P(t, v[3]), p) > 0;
    const double *q[4];
    for (int i = 0; i < 4; i++)
        q[i] = i == k ? p : P(t, v[i]);
    int o = dl_orient3d(q[0], q[1], q[2], q[3]);
    if (o != 0)
        return o > 0;
    const int *f = DL_FACE[k];
    return dl_incircle_sos(P(t, v[f[0]]), P(t, v[f[1]]), P(t, v[f[2]]),
                           p) > 0;
}

static int in_conflict(const dl_tri *t, int32_t s, const double *p)
{
    return conflicts(t, t->tet + 4 * (size_t)s, p);
}

/* in_conflict for a probe: a finite tet's sphere comes from the cache, and
 * only what its filter cannot tell goes to the exact predicate. */
static int probe_conflict(dl_tri *t, int32_t s, const double *p)
{
    const int32_t *v = t->tet + 4 * (size_t)s;
    if (t->sph == NULL || v[0] < 0 || v[1] < 0 || v[2] < 0 || v[3] < 0)
        return conflicts(t, v, p);
    sphere_slot *c = t->sph + ((uint32_t)s * 2654435761u >> (32 - SPH_BITS));
    if (c->slot != s || c->epoch != t->sph_epoch ||
        memcmp(c->v, v, sizeof c->v) != 0) {
        c->slot = s;
        memcpy(c->v, v, sizeof c->v);
        c->epoch = t->sph_epoch;
        dl_sphere_init(&c->s, P(t, v[0]), P(t, v[1]), P(t, v[2]), P(t, v[3]));
    }
    int side = dl_sphere_side(&c->s, p);
    return side != 0 ? side > 0 : conflicts(t, v, p);
}

/* Are the four vertices v of a tet all finite and on side k? */
static inline int on_side(const int32_t *v, const uint8_t *side, int k)
{
    for (int i = 0; i < 4; i++)
        if (v[i] < 0 || side[v[i]] != k)
            return 0;
    return 1;
}

/* In a region's view, is tet s one it must not change: infinite, or with a
 * vertex on the other side? Always 0 outside a view. */
static inline int foreign(const dl_tri *t, int32_t s)
{
    return t->side != NULL &&
           !on_side(t->tet + 4 * (size_t)s, t->side, t->region);
}

/* Visibility walk from tet s to a tet in conflict with p: a finite tet
 * containing p, or an infinite tet whose hull face p sees. In a region's
 * view, -1 when the walk leaves the region. */
static int32_t locate(dl_tri *t, const double *p, int32_t s)
{
    if (s < 0 || s >= t->ns || t->tet[4 * (size_t)s] == DL_DEAD)
        s = t->last;
    int k = inf_pos(t->tet + 4 * (size_t)s);
    if (k >= 0)
        s = t->nbr[4 * (size_t)s + k] >> 2;
    for (;;) {
        const int32_t *v = t->tet + 4 * (size_t)s;
        if (foreign(t, s))
            return -1;
        if (inf_pos(v) >= 0)
            return s;
        int r = (int)(next_rng(t) & 3), moved = 0;
        for (int j = 0; j < 4 && !moved; j++) {
            int i = (r + j) & 3;
            const int *f = DL_FACE[i];
            if (dl_orient3d(P(t, v[f[0]]), P(t, v[f[1]]), P(t, v[f[2]]),
                            p) > 0) {
                s = t->nbr[4 * (size_t)s + i] >> 2;
                moved = 1;
            }
        }
        if (!moved)
            return s;
    }
}

/* ---------- gluing new tets around an apex ---------- */

/* Makes the edge table hold at least 4 * nfaces slots, all empty (-1), and
 * returns the power of two to use: only as many slots as this cavity needs,
 * so that probing stays within a few cache lines. */
static int32_t edge_table(dl_tri *t, int32_t nfaces)
{
    int32_t need = 16;
    while (need < 4 * nfaces)
        need *= 2;
    if (need > t->ecap) {
        int64_t *k = realloc(t->ekey, (size_t)need * sizeof *k);
        if (k == NULL)
            return -1;
        t->ekey = k;
        int32_t *v = realloc(t->eval, (size_t)need * sizeof *v);
        if (v == NULL)
            return -1;
        t->eval = v;
        for (int32_t i = t->ecap; i < need; i++)
            t->ekey[i] = -1;
        t->ecap = need;
    }
    return need;
}

/* The tets in t->fresh all have their apex at position 3 and faces 0..2
 * still unlinked: link them to each other by the edge each face shares.
 * Their bases (vertices 0, 1, 2) are oriented alike as seen from the apex,
 * so two neighbours run their shared edge in opposite directions: every
 * face enters its base edge directed, then finds its partner under the
 * reversed one. An undirected table had to decide per edge whether it was
 * the first or the second to come, and which end was the smaller: coin
 * flips that the branch predictor lost, a quarter of a build's time. The
 * table and the counts live in locals, as nbr_set's int32 stores could
 * otherwise change t's fields for all the compiler knows. */
static int glue_fresh(dl_tri *t)
{
    /* face i of a fresh tet holds the apex and base edge v[i+1] -> v[i+2] */
    static const int edge[3][2] = {{1, 2}, {2, 0}, {0, 1}};
    int32_t nf = t->fresh.n;
    int32_t size = edge_table(t, 3 * nf);
    if (size < 0 || ivec_reserve(&t->eused, 3 * nf) != DL_OK)
        return DL_ENOMEM;
    uint32_t mask = (uint32_t)size - 1;
    int64_t *ekey = t->ekey;
    int32_t *eval = t->eval, *used = t->eused.a, nused = 0;
    const int32_t *fresh = t->fresh.a;
    for (int32_t k = 0; k < nf; k++) {
        int32_t s = fresh[k];
        const int32_t *v = t->tet + 4 * (size_t)s;
        for (int i = 0; i < 3; i++) {
            int64_t key = ((int64_t)(v[edge[i][0]] + 2) << 32) |
                          (uint32_t)(v[edge[i][1]] + 2);
            uint32_t h = (uint32_t)((uint64_t)key * 0x9E3779B97F4A7C15ull
                                    >> 40) & mask;
            while (ekey[h] != -1)
                h = (h + 1) & mask;
            ekey[h] = key;
            eval[h] = 4 * s + i;
            used[nused++] = (int32_t)h;
        }
    }
    int rc = DL_OK;
    for (int32_t k = 0; k < nf && rc == DL_OK; k++) {
        int32_t s = fresh[k];
        const int32_t *v = t->tet + 4 * (size_t)s;
        for (int i = 0; i < 3; i++) {
            int64_t key = ((int64_t)(v[edge[i][1]] + 2) << 32) |
                          (uint32_t)(v[edge[i][0]] + 2);
            uint32_t h = (uint32_t)((uint64_t)key * 0x9E3779B97F4A7C15ull
                                    >> 40) & mask;
            while (ekey[h] != key && ekey[h] != -1)
                h = (h + 1) & mask;
            if (ekey[h] == -1) {
                rc = DL_EINTERNAL; /* the fresh tets do not close up */
                break;
            }
            /* each face writes its own side: the partner writes the other */
            if ((rc = nbr_set(t, 4 * s + i, eval[h])) != DL_OK)
                break;
        }
    }
    for (int32_t k = 0; k < nused; k++)
        ekey[used[k]] = -1;
    return rc;
}

/* ---------- insertion ---------- */

/* The cavity of p: the tets in conflict with it, by flood from c (one of
 * them), appended to cav, and the faces on its boundary, as 4s+i, appended
 * to bnd; reached tets are stamped in (in the cavity) or in + 1. guard != 0
 * (a probe): reaching a tet stamped since guard, by an earlier cavity of the
 * probe, stops the flood with 1, as the insertions may then interact. In a
 * region's view, a foreign tet in conflict stops it with DEFER; foreign
 * tets are never stamped, as their marks belong to no view. */
static int grow_cavity(dl_tri *t, int32_t c, const double *p, uint32_t in,
                       uint32_t guard, ivec *cav, ivec *bnd)
{
    uint32_t out = in + 1;
    t->mark[c] = in;
    if (ivec_push(cav, c) != DL_OK)
        return DL_ENOMEM;
    for (int32_t k = cav->n - 1; k < cav->n; k++) {
        int32_t s = cav->a[k];
        for (int i = 0; i < 4; i++) {
            int32_t n = t->nbr[4 * (size_t)s + i] >> 2;
            __builtin_prefetch(t->tet + 4 * (size_t)n);
            __builtin_prefetch(t->mark + n);
            __builtin_prefetch(t->nbr + 4 * (size_t)n);
        }
        for (int i = 0; i < 4; i++) {
            int32_t n = t->nbr[4 * (size_t)s + i] >> 2;
            if (foreign(t, n)) {
                if (in_conflict(t, n, p))
                    return DEFER;
                if (ivec_push(bnd, 4 * s + i) != DL_OK)
                    return DL_ENOMEM;
                continue;
            }
            uint32_t m = t->mark[n];
            if (m == in)
                continue;
            if (guard != 0 && m != out && m - guard < in - guard)
                return 1;
            int rc;
            if (m != out && (guard != 0 ? probe_conflict(t, n, p)
                                        : in_conflict(t, n, p))) {
                t->mark[n] = in;
                rc = ivec_push(cav, n);
            } else {
                t->mark[n] = out;
                rc = ivec_push(bnd, 4 * s + i);
            }
            if (rc != DL_OK)
                return rc;
        }
    }
    return DL_OK;
}

/* Bowyer-Watson insertion of vertex v (coordinates already in xyz). In a
 * region's view, DEFER (nothing changed) when the cavity is not the
 * region's or its slots would not hold the new tets. */
static int insert_vertex(dl_tri *t, int32_t v, int32_t hint)
{
    const double *p = P(t, v);
    int32_t c = locate(t, p, hint);
    if (c < 0)
        return DEFER;
    if (!in_conflict(t, c, p))
        return DL_EGEOM; /* p coincides with a vertex */
    t->cav.n = t->bnd.n = t->fresh.n = 0;
    int rc = grow_cavity(t, c, p, stamps(t, 2), 0, &t->cav, &t->bnd);
    if (rc != DL_OK)
        return rc;
    if (t->side != NULL) {
        /* new tets take dead slots first, then fresh ones: never a grow */
        int32_t reuse = t->nfree < t->bnd.n ? t->nfree : t->bnd.n;
        if (t->bnd.n - reuse > t->cap_t - t->ns)
            return DEFER;
        t->nfree += t->cav.n - reuse;
    }
    for (int32_t k = 0; k < t->bnd.n; k++) {
        int32_t f = t->bnd.a[k], s = f >> 2, i = f & 3, ns;
        const int32_t *sv = t->tet + 4 * (size_t)s;
        int32_t a = sv[DL_FACE[i][0]], b = sv[DL_FACE[i][1]],
                cc = sv[DL_FACE[i][2]];
        if ((rc = tet_new(t, a, cc, b, v, &ns)) != DL_OK)
            return rc;
        /* tet_new may have moved the arrays; outer is read afterwards */
        int32_t outer = t->nbr[(size_t)f];
        if (link2(t, 4 * ns + 3, outer) != DL_OK ||
            ivec_push(&t->fresh, ns) != DL_OK)
            return DL_ENOMEM;
        t->mark[ns] = 0;
    }
    for (int32_t k = 0; k < t->cav.n; k++)
        if (tet_kill(t, t->cav.a[k]) != DL_OK)
            return DL_ENOMEM;
    if ((rc = glue_fresh(t)) != DL_OK)
        return rc;
    for (int32_t k = 0; k < t->fresh.n; k++)
        set_vtet(t, t->fresh.a[k]);
    t->last = t->fresh.a[0];
    return DL_OK;
}

/* ---------- probing an insertion ---------- */

int dl_tri_probe(dl_tri *t, int m, const double *p, const int32_t *hint)
{
    if (t->sph == NULL) {
        /* without it the probes are only slower */
        t->sph = calloc((size_t)1 << SPH_BITS, sizeof *t->sph);
        if (t->sph_epoch == 0)
            t->sph_epoch = 1;
    }
    uint32_t guard = stamps(t, 2 * (uint32_t)m);
    t->pcav.n = t->pbnd.n = 0;
    t->pstart[0] = 0;
    t->pguard = t->pnext = guard;
    for (int k = 0; k < m; k++) {
        const double *x = p + 3 * k;
        int32_t c = locate(t, x, hint[k]);
        if (!probe_conflict(t, c, x))
            return DL_EGEOM;
        if (t->mark[c] - guard < t->pnext - guard)
            return 0; /* in or next to an earlier cavity */
        t->pnext += 2;
        int rc = grow_cavity(t, c, x, t->pnext - 2, guard, &t->pcav,
                             &t->pbnd);
        if (rc != DL_OK)
            return rc == 1 ? 0 : rc;
        t->pstart[k + 1] = t->pbnd.n;
    }
    return 1;
}

int32_t dl_tri_probe_dead(const dl_tri *t, const int32_t **slots)
{
    *slots = t->pcav.a;
    return t->pcav.n;
}

const int32_t *dl_tri_probe_faces(const dl_tri *t, int k, int32_t *n)
{
    *n = t->pstart[k + 1] - t->pstart[k];
    return t->pbnd.a + t->pstart[k];
}

int dl_tri_probe_hit(const dl_tri *t, int32_t s)
{
    uint32_t d = t->mark[s] - t->pguard;
    return d < t->pnext - t->pguard && (d & 1) == 0;
}

int dl_tri_fresh(const dl_tri *t, int32_t s)
{
    return t->in_tx && t->born[s] == t->tx_id;
}

/* ---------- building ---------- */

static int reserve_points(dl_tri *t, int32_t np)
{
    if (np <= t->cap_p)
        return DL_OK;
    double *x = dl_big_realloc(t->xyz, (size_t)np * 3 * sizeof *x);
    if (x == NULL)
        return DL_ENOMEM;
    t->xyz = x;
    int32_t *vt = dl_big_realloc(t->vtet, (size_t)np * sizeof *vt);
    if (vt == NULL)
        return DL_ENOMEM;
    t->vtet = vt;
    t->cap_p = np;
    return DL_OK;
}

static void reset(dl_tri *t)
{
    t->ns = 0;
    t->free_head = -1;
    t->last = -1;
    t->in_tx = 0;
    t->rng = 12345u;
}

static int collinear(const double *a, const double *b, const double *c)
{
    /* exact: all three coordinate projections have zero orientation,
     * each computed as an orient3d of points lifted to a plane */
    for (int ax = 0; ax < 3; ax++) {
        int i = (ax + 1) % 3, j = (ax + 2) % 3;
        double A[3] = {a[i], a[j], 0}, B[3] = {b[i], b[j], 0},
               C[3] = {c[i], c[j], 0}, D[3] = {0, 0, 1};
        if (dl_orient3d(A, B, C, D) != 0)
            return 0;
    }
    return 1;
}

/* Finds four affinely independent points, in order of appearance. */
static int first_simplex(const dl_tri *t, const int32_t *order, int32_t n,
                         int32_t q[4])
{
    int32_t k = 1;
    q[0] = order[0];
    q[1] = order[1];
    for (k = 2; k < n && collinear(P(t, q[0]), P(t, q[1]), P(t, order[k]));)
        k++;
    if (k == n)
        return DL_EGEOM;
    q[2] = order[k];
    for (k = 2; k < n; k++) {
        int o = dl_orient3d(P(t, q[0]), P(t, q[1]), P(t, q[2]),
                            P(t, order[k]));
        if (o != 0) {
            q[3] = order[k];
            if (o < 0) { int32_t x = q[1]; q[1] = q[2]; q[2] = x; }
            return DL_OK;
        }
    }
    return DL_EGEOM;
}

static int make_first_tet(dl_tri *t, const int32_t q[4])
{
    int32_t s, h;
    int rc = tet_new(t, q[0], q[1], q[2], q[3], &s);
    if (rc != DL_OK)
        return rc;
    t->fresh.n = 0;
    for (int i = 0; i < 4; i++) {
        const int32_t *v = t->tet + 4 * (size_t)s;
        rc = tet_new(t, v[DL_FACE[i][0]], v[DL_FACE[i][1]], v[DL_FACE[i][2]],
                     DL_VINF, &h);
        if (rc != DL_OK || (rc = link2(t, 4 * s + i, 4 * h + 3)) != DL_OK ||
            (rc = ivec_push(&t->fresh, h)) != DL_OK)
            return rc;
    }
    if ((rc = glue_fresh(t)) != DL_OK)
        return rc;
    set_vtet(t, s);
    t->last = s;
    return DL_OK;
}

/* ---------- building the last rounds in two regions at once ----------
 *
 * A big build's last BRIO rounds insert on both sides of a plane at once:
 * the plane cuts the widest axis at the points' median. Each side has a view
 * of the triangulation that shares its arrays but changes only the tets
 * whose four vertices lie on that side, in slots of its own. A walk or a
 * cavity that meets another tet defers the point to the serial end of the
 * round. As the views never write what the other reads, each does what it
 * would do alone, so the result is the same on one thread or two (and the
 * triangulation itself is unique, see the top of this file). */
#define PAR_MIN 65536 /* points: smaller builds stay serial */
#define PAR_FROM 32   /* parallel rounds start once np / PAR_FROM are in */
#define PAR_ROUND 8192 /* and hold this many points at least */

typedef struct region_job {
    dl_tri view;
    const int32_t *pts; /* the round's points on this side, in order */
    int32_t npts;
    ivec later;         /* those deferred */
    int rc;
} region_job;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Which side of the median plane of the widest axis each point is on (from
 * a strided sample of at most 2^16 coordinates, enough to balance). */
static int split_sides(const dl_tri *t, uint8_t *side)
{
    double lo[3], hi[3];
    for (int j = 0; j < 3; j++)
        lo[j] = hi[j] = t->xyz[j];
    for (int32_t v = 1; v < t->np; v++)
        for (int j = 0; j < 3; j++) {
            double x = P(t, v)[j];
            lo[j] = x < lo[j] ? x : lo[j];
            hi[j] = x > hi[j] ? x : hi[j];
        }
    int ax = 0;
    for (int j = 1; j < 3; j++)
        if (hi[j] - lo[j] > hi[ax] - lo[ax])
            ax = j;
    int32_t step = t->np / 65536 + 1, m = (t->np + step - 1) / step;
    double *x = malloc((size_t)m * sizeof *x);
    if (x == NULL)
        return DL_ENOMEM;
    for (int32_t k = 0; k < m; k++)
        x[k] = P(t, k * step)[ax];
    qsort(x, (size_t)m, sizeof *x, cmp_double);
    double cut = x[m / 2];
    free(x);
    for (int32_t v = 0; v < t->np; v++)
        side[v] = P(t, v)[ax] >= cut;
    return DL_OK;
}

/* A tet of side k to start the round's walks from: that of the first
 * point of side k in the previous round prev[0..n) whose tet is the side's.
 * Rounds follow the same Hilbert curve, so it lies near the first point of
 * side k in this round. */
static int32_t region_start(const dl_tri *t, const uint8_t *side, int k,
                            const int32_t *prev, int32_t n)
{
    for (int32_t j = 0; j < n; j++) {
        int32_t v = prev[j], s = t->vtet[v];
        if (side[v] == k && s >= 0 && on_side(t->tet + 4 * (size_t)s, side, k))
            return s;
    }
    return -1;
}

/* Side k's view: t's arrays, with fresh slots [lo, hi) and its own scratch,
 * stamps and walk. */
static void view_open(dl_tri *v, const dl_tri *t, const uint8_t *side,
                      int k, int32_t lo, int32_t hi, int32_t start)
{
    memset(v, 0, sizeof *v);
    v->np = t->np;
    v->cap_p = t->cap_p;
    v->xyz = t->xyz;
    v->vtet = t->vtet;
    v->tet = t->tet;
    v->nbr = t->nbr;
    v->mark = t->mark;
    v->born = t->born;
    v->ns = lo;
    v->cap_t = hi;
    v->stamp = t->stamp;
    v->free_head = -1;
    v->last = start;
    v->rng = 12345u + (uint32_t)k;
    v->side = side;
    v->region = (uint8_t)k;
}

/* Gives t the slots the view freed or left unused in [view->ns, hi). */
static void view_close(dl_tri *t, dl_tri *v, int32_t hi)
{
    for (int32_t s = v->ns; s < hi; s++)
        free_push(t, s);
    while (v->free_head >= 0) {
        int32_t s = v->free_head;
        v->free_head = t->nbr[4 * (size_t)s];
        free_push(t, s);
    }
    if (v->stamp > t->stamp)
        t->stamp = v->stamp;
    if (v->last >= 0)
        t->last = v->last;
    ivec *vs[] = {&v->cav, &v->bnd, &v->fresh, &v->eused};
    for (size_t i = 0; i < sizeof vs / sizeof vs[0]; i++)
        ivec_free(vs[i]);
    free(v->ekey);
    free(v->eval);
}

static void region_run(void *ctx, int32_t k)
{
    region_job *j = (region_job *)ctx + k;
    for (int32_t i = 0; i < j->npts && j->rc == DL_OK; i++) {
        int rc = j->view.last < 0
                     ? DEFER : insert_vertex(&j->view, j->pts[i],
                                             j->view.last);
        j->rc = rc == DEFER ? ivec_push(&j->later, j->pts[i]) : rc;
    }
}

/* Inserts the round pts[0..n) (skipping the first tet's q), each side in
 * its view, then the deferred points serially; prev[0..nprev) is the round
 * before. buf holds n entries. rate[k]: fresh slots a point of side k took
 * in the round before (0: none yet), updated. */
static int build_round(dl_tri *t, const uint8_t *side, const int32_t *pts,
                       int32_t n, const int32_t q[4], int32_t *buf,
                       const int32_t *prev, int32_t nprev, double rate[2],
                       int threads)
{
    region_job job[2];
    int32_t cnt[2] = {0, 0};
    for (int32_t k = 0; k < n; k++)
        cnt[side[pts[k]]]++;
    int32_t at[2] = {0, cnt[0]};
    for (int32_t k = 0; k < n; k++) {
        int32_t v = pts[k];
        if (v != q[0] && v != q[1] && v != q[2] && v != q[3])
            buf[at[side[v]]++] = v;
    }
    /* slots: about 6.5 new tets a point, a little more each round (so 5%
     * over the last round's rate); what a side leaves unused stays dead,
     * and a side that runs out defers its remaining points */
    int64_t room[2];
    for (int k = 0; k < 2; k++)
        room[k] = (int64_t)((rate[k] > 0 ? 1.05 * rate[k] : 7.0) * cnt[k])
                  + 4096;
    int64_t base = t->ns;
    if (base + room[0] + room[1] > MAX_TETS)
        return DL_ERANGE;
    int rc = grow_tets(t, (int32_t)(base + room[0] + room[1]));
    if (rc != DL_OK)
        return rc;
    if (t->stamp > UINT32_MAX / 2) {
        memset(t->mark, 0, (size_t)t->cap_t * sizeof *t->mark);
        t->stamp = 0;
    }
    int32_t lo[2] = {(int32_t)base, (int32_t)(base + room[0])};
    for (int k = 0; k < 2; k++) {
        view_open(&job[k].view, t, side, k, lo[k], lo[k] + (int32_t)room[k],
                  region_start(t, side, k, prev, nprev));
        job[k].pts = buf + (k ? cnt[0] : 0);
        job[k].npts = at[k] - (k ? cnt[0] : 0);
        job[k].later = (ivec){0};
        job[k].rc = DL_OK;
    }
    if (threads >= 2)
        rc = dl_parallel_each(2, region_run, job);
    else
        for (int k = 0; k < 2; k++)
            region_run(job, k);
    for (int k = 0; k < 2; k++)
        if (job[k].npts > 0)
            rate[k] = (double)(job[k].view.ns - lo[k]) / job[k].npts;
    t->ns = job[1].view.ns;
    view_close(t, &job[0].view, lo[1]);
    view_close(t, &job[1].view, job[1].view.ns);
    for (int k = 0; k < 2; k++) {
        if (rc == DL_OK)
            rc = job[k].rc;
        for (int32_t i = 0; rc == DL_OK && i < job[k].later.n; i++)
            rc = insert_vertex(t, job[k].later.a[i], t->last);
        ivec_free(&job[k].later);
    }
    return rc;
}

/* Triangulates xyz in the given insertion order (BRIO rounds). */
static int build_ordered(dl_tri *t, const double *xyz, int32_t np,
                         const int32_t *order, int threads)
{
    reset(t);
    int rc = reserve_points(t, np);
    if (rc != DL_OK)
        return rc;
    memcpy(t->xyz, xyz, (size_t)np * 3 * sizeof *xyz);
    points_moved(t);
    t->np = np;
    for (int32_t v = 0; v < np; v++)
        t->vtet[v] = -1;
    if (np < 4)
        return DL_EGEOM;
    int32_t q[4];
    if ((rc = first_simplex(t, order, np, q)) != DL_OK)
        return rc;
    if ((rc = reserve_tets(t, np)) != DL_OK ||
        (rc = make_first_tet(t, q)) != DL_OK)
        return rc;
    uint8_t *side = NULL;
    int32_t *buf = NULL;
    double rate[2] = {0, 0};
    for (int32_t k = 0, prev = 0; rc == DL_OK && k < np;) {
        int32_t end = dl_order_brio_end(np, k);
        if (np < PAR_MIN || k < np / PAR_FROM || end - k < PAR_ROUND) {
            for (int32_t i = k; rc == DL_OK && i < end; i++) {
                int32_t v = order[i];
                if (v != q[0] && v != q[1] && v != q[2] && v != q[3])
                    rc = insert_vertex(t, v, t->last);
            }
        } else {
            if (side == NULL) {
                side = malloc((size_t)np);
                buf = malloc((size_t)np * sizeof *buf);
                rc = side && buf ? split_sides(t, side) : DL_ENOMEM;
            }
            if (rc == DL_OK)
                rc = build_round(t, side, order + k, end - k, q, buf,
                                 order + prev, k - prev, rate, threads);
        }
        prev = k;
        k = end;
    }
    free(side);
    free(buf);
    return rc;
}

/* New blocks for a spare pair of slots slots each, with their pages
 * faulted in when touch is set; both or neither. [fails: oom] */
static int spare_blocks(int64_t slots, int touch, int32_t *b[2])
{
    size_t bytes = (size_t)slots * 4 * sizeof(int32_t);
    for (int a = 0; a < 2; a++) {
        char *p = dl_big_realloc(NULL, bytes);
        b[a] = (int32_t *)p;
        for (size_t k = 0; touch && p != NULL && k < bytes; k += 4096)
            p[k] = 0;
    }
    if (b[0] != NULL && b[1] != NULL)
        return DL_OK;
    free(b[0]);
    free(b[1]);
    b[0] = b[1] = NULL;
    return DL_ENOMEM;
}

/* Blocks from spare_blocks become t's spare, in place of the old one. */
static void set_spare(dl_tri *t, int32_t *b[2], int32_t slots)
{
    dl_tri_drop_spare(t);
    t->spare_tet = b[0];
    t->spare_nbr = b[1];
    t->spare_cap = slots;
}

/* The least finite vertex of a live tet. */
static int32_t least_finite(const int32_t *v)
{
    int32_t lo = INT32_MAX;
    for (int i = 0; i < 4; i++)
        if (v[i] >= 0 && v[i] < lo)
            lo = v[i];
    return lo;
}

/* sort_slots on half k of the slots: stage 0 writes each slot's key (its
 * least vertex, -1 when dead) into id, stage 1, once id holds the new
 * places, writes the tets there with their neighbours renamed. */
typedef struct slot_job {
    dl_tri *t;
    int32_t *id;
    int stage;
} slot_job;

static void slot_half(void *arg, int32_t k)
{
    slot_job *j = arg;
    dl_tri *t = j->t;
    int32_t lo, hi;
    dl_half(t->ns, k, &lo, &hi);
    for (int32_t s = lo; s < hi; s++) {
        const int32_t *v = t->tet + 4 * (size_t)s;
        if (j->stage == 0) {
            j->id[s] = v[0] == DL_DEAD ? -1 : least_finite(v);
            continue;
        }
        if (v[0] == DL_DEAD)
            continue;
        size_t to = 4 * (size_t)j->id[s];
        for (int i = 0; i < 4; i++) {
            int32_t f = t->nbr[4 * (size_t)s + i];
            t->spare_tet[to + i] = v[i];
            t->spare_nbr[to + i] = 4 * j->id[f >> 2] + (f & 3);
        }
    }
}

/* Renumbers the live slots by their least finite vertex (slot order
 * within one vertex), dropping the dead ones. The points are in Hilbert
 * order, so a star's tets then lie together in memory, where the
 * insertions had scattered them over the whole array, and the phases after
 * a build walk the points in index order (1M jittered periodic points at
 * target 10: the pass 3.3 -> 3.0 s, the repair 6.0 -> 5.3 s, the output
 * 1.5 -> 1.3 s). The tets go to a spare pair of arrays,
 * which the old ones become: the next sort (the rebuild's) finds memory
 * that has been touched already. The same slots whatever threads is. */
static int sort_slots(dl_tri *t, int threads)
{
    slot_job j = {t, malloc((size_t)(t->ns > 0 ? t->ns : 1) *
                            sizeof(int32_t)), 0};
    int rc = DL_ENOMEM;
    if (j.id == NULL)
        goto done;
    dl_parallel_halves(threads, slot_half, &j);
    int32_t live = dl_parallel_places(threads, t->ns, t->np, j.id, NULL);
    if (live < 0)
        goto done;
    if (t->spare_cap < live) {
        /* as large as the arrays now: the next build into them need not
         * grow them. Fresh blocks: the old spare's contents are stale, a
         * realloc would copy them. */
        int32_t *b[2];
        dl_tri_drop_spare(t);
        if (spare_blocks(t->cap_t, 0, b) != DL_OK)
            goto done; /* spare_cap stays 0: the next sort starts over */
        set_spare(t, b, t->cap_t);
    }
    j.stage = 1;
    dl_parallel_halves(threads, slot_half, &j);
    for (int32_t v = 0; v < t->np; v++)
        if (t->vtet[v] >= 0)
            t->vtet[v] = j.id[t->vtet[v]];
    t->last = live > 0 ? 0 : -1;
    int32_t *x = t->tet;
    t->tet = t->spare_tet;
    t->spare_tet = x;
    x = t->nbr;
    t->nbr = t->spare_nbr;
    t->spare_nbr = x;
    /* the arrays swapped in hold spare_cap slots, the marks and births
     * cap_t; the old arrays hold cap_t at least */
    int32_t cap = t->spare_cap < t->cap_t ? t->spare_cap : t->cap_t;
    t->spare_cap = t->cap_t;
    t->cap_t = cap;
    /* the per-slot marks and births are stale: clear what was used */
    memset(t->mark, 0, (size_t)t->ns * sizeof *t->mark);
    memset(t->born, 0, (size_t)t->ns * sizeof *t->born);
    t->ns = live;
    t->free_head = -1;
    points_moved(t); /* the sphere cache is by slot */
    rc = DL_OK;
done:
    free(j.id);
    return rc;
}

/* A large build on two threads into a triangulation without a spare for
 * its sort: the build on the caller's thread (job 0) while a second one
 * (job 1) makes the spare and faults its pages in. The build's first
 * rounds run on one core, and a sort into new memory spent 0.25 s of its
 * 0.4 s waiting for the kernel to zero pages (1M points). */
typedef struct build_job {
    dl_tri *t;
    const double *xyz;
    const int32_t *order;
    int32_t np;
    int threads, rc;
    int32_t *spare[2];
    int64_t slots;
} build_job;

static void build_task(void *arg, int32_t k)
{
    build_job *j = arg;
    if (k == 0) {
        j->rc = build_ordered(j->t, j->xyz, j->np, j->order, j->threads);
        return;
    }
    (void)spare_blocks(j->slots, 1, j->spare); /* else sort_slots makes
                                                * one */
}

static int build_with_spare(dl_tri *t, const double *xyz, int32_t np,
                            const int32_t *order, int threads)
{
    build_job j = {t, xyz, order, np, threads, DL_OK, {NULL, NULL},
                   7 * (int64_t)np};
    if (threads < 2 || np < PAR_MIN || t->spare_cap >= j.slots ||
        j.slots > MAX_TETS)
        return build_ordered(t, xyz, np, order, threads);
    dl_parallel_halves(threads, build_task, &j);
    if (j.spare[0] != NULL)
        set_spare(t, j.spare, (int32_t)j.slots);
    return j.rc;
}

int dl_tri_build(dl_tri *t, const double *xyz, int32_t np, uint64_t seed,
                 int threads, dl_err *err)
{
    if (np < 4)
        return dl_err_set(err, DL_EGEOM, "need at least 4 points, got %d",
                          (int)np);
    int32_t *order = malloc((size_t)np * sizeof *order);
    if (order == NULL)
        return oom(err);
    int rc = dl_order_brio(xyz, np, seed, threads, order);
    if (rc == DL_OK)
        rc = build_with_spare(t, xyz, np, order, threads);
    if (rc == DL_OK)
        rc = sort_slots(t, threads);
    free(order);
    if (rc == DL_ENOMEM)
        return oom(err);
    if (rc == DL_ERANGE)
        return dl_err_set(err, rc, "more than 2^29 tetrahedra");
    if (rc == DL_EGEOM)
        return dl_err_set(err, rc, "points are coplanar or repeated");
    return rc;
}

/* ---------- stars and removal ---------- */

/* Flood over the faces that contain v, with visited slots in an
 * open-addressing set of hs entries (this runs in the pass's threads, so it
 * cannot use the per-slot marks). Returns -1 when the set is too small. */
static int star_with(const dl_tri *t, int32_t v, int32_t *out, int cap,
                     int32_t *set, int32_t *stack, uint32_t hs)
{
    int32_t s0 = t->vtet[v];
    int n = 0, top = 0, nvisit = 1;
    for (uint32_t i = 0; i < hs; i++)
        set[i] = -1;
    set[((uint32_t)s0 * 2654435761u) & (hs - 1)] = s0;
    stack[top++] = s0;
    while (top > 0) {
        int32_t s = stack[--top];
        if (n < cap)
            out[n] = s;
        n++;
        const int32_t *tv = t->tet + 4 * (size_t)s;
        for (int i = 0; i < 4; i++) {
            if (tv[i] == v)
                continue;
            int32_t m = t->nbr[4 * (size_t)s + i] >> 2;
            uint32_t h = ((uint32_t)m * 2654435761u) & (hs - 1);
            while (set[h] != -1 && set[h] != m)
                h = (h + 1) & (hs - 1);
            if (set[h] == m)
                continue;
            if (++nvisit > (int)(hs / 2))
                return -1;
            set[h] = m;
            stack[top++] = m;
            /* its rows are read when it is popped: start the loads now,
             * so that the misses of a star overlap (the flood is memory
             * bound at 1M points) */
            __builtin_prefetch(t->tet + 4 * (size_t)m);
            __builtin_prefetch(t->nbr + 4 * (size_t)m);
        }
    }
    return n;
}

int dl_tri_star(const dl_tri *t, int32_t v, int32_t *out, int cap)
{
    /* a typical star has 20-40 tets: start small, the set is cleared on
     * every call and that clearing is the cost */
    enum { HS = 128, HS2 = 1024 };
    if (t->vtet[v] < 0)
        return 0;
    int32_t set[HS2], stack[HS2 / 2 + 4];
    int n = star_with(t, v, out, cap, set, stack, HS);
    if (n < 0)
        n = star_with(t, v, out, cap, set, stack, HS2);
    for (uint32_t hs = 2 * HS2; n < 0 && hs <= (1u << 26); hs *= 2) {
        /* a huge star (a point at the centre of a sphere of points) */
        int32_t *big = malloc((size_t)hs * 3 / 2 * sizeof *big + 16);
        if (big == NULL)
            return -(1 << 30);
        n = star_with(t, v, out, cap, big, big + hs, hs);
        free(big);
    }
    if (n < 0)
        return -(1 << 30);
    return n > cap ? -n : n;
}

static int collect_star(dl_tri *t, int32_t v)
{
    int cap = t->star.cap > 0 ? t->star.cap : 256;
    for (;;) {
        if (t->star.cap < cap) {
            int32_t *a = realloc(t->star.a, (size_t)cap * sizeof *a);
            if (a == NULL)
                return DL_ENOMEM;
            t->star.a = a;
            t->star.cap = cap;
        }
        int n = dl_tri_star(t, v, t->star.a, cap);
        if (n >= 0) {
            t->star.n = n;
            return DL_OK;
        }
        if (n == -(1 << 30))
            return DL_EGEOM;
        cap = 2 * -n;
    }
}

/* Link vertices of the star (finite ones, in order of first appearance),
 * each also entered in an open-addressing table by id for local_id (-1
 * empty, at most a sixth full: a star tet brings at most three): scans of
 * the list took a sixth of a removal, quadratic in the link. */
static inline uint32_t link_hash(const dl_tri *t, int32_t w)
{
    return ((uint32_t)w * 2654435761u >> 7) & t->lmask;
}

static int collect_link(dl_tri *t, int32_t v)
{
    uint32_t size = 64;
    while (size < 6 * (uint32_t)t->star.n)
        size *= 2;
    if (size > t->lcap) {
        int32_t *k = realloc(t->lkey, size * sizeof *k);
        if (k == NULL)
            return DL_ENOMEM;
        t->lkey = k;
        int32_t *x = realloc(t->lval, size * sizeof *x);
        if (x == NULL)
            return DL_ENOMEM;
        t->lval = x;
        t->lcap = size;
    }
    t->lmask = size - 1;
    memset(t->lkey, 0xff, size * sizeof *t->lkey);
    t->link.n = 0;
    for (int32_t k = 0; k < t->star.n; k++) {
        const int32_t *tv = t->tet + 4 * (size_t)t->star.a[k];
        for (int i = 0; i < 4; i++) {
            int32_t w = tv[i];
            if (w == v || w == DL_VINF)
                continue;
            uint32_t h = link_hash(t, w);
            while (t->lkey[h] != -1 && t->lkey[h] != w)
                h = (h + 1) & t->lmask;
            if (t->lkey[h] == w)
                continue;
            t->lkey[h] = w;
            t->lval[h] = t->link.n;
            if (ivec_push(&t->link, w) != DL_OK)
                return DL_ENOMEM;
        }
    }
    return DL_OK;
}

static int32_t local_id(const dl_tri *t, int32_t g)
{
    if (g == DL_VINF)
        return DL_VINF;
    for (uint32_t h = link_hash(t, g); t->lkey[h] != -1;
         h = (h + 1) & t->lmask)
        if (t->lkey[h] == g)
            return t->lval[h];
    return -3;
}

/* Is face i of local tet s the oriented triangle (a,b,c) up to rotation? */
static int face_is(const dl_tri *L, int32_t s, int i, const int32_t f[3])
{
    const int32_t *v = L->tet + 4 * (size_t)s;
    int32_t g[3] = {v[DL_FACE[i][0]], v[DL_FACE[i][1]], v[DL_FACE[i][2]]};
    for (int r = 0; r < 3; r++)
        if (g[r] == f[0] && g[(r + 1) % 3] == f[1] && g[(r + 2) % 3] == f[2])
            return 1;
    return 0;
}

static uint32_t face_key(int32_t a, int32_t b, int32_t c)
{
    if (a > b) { int32_t x = a; a = b; b = x; }
    if (b > c) { int32_t x = b; b = c; c = x; }
    if (a > b) { int32_t x = a; a = b; b = x; }
    return (uint32_t)(a + 2) | (uint32_t)(b + 2) << 11 |
           (uint32_t)(c + 2) << 22;
}

/* Marks the hole's boundary in the local triangulation and seeds the
 * flood fill with the local tets just inside it: a local face is on the
 * boundary when it is a star face opposite v with the same orientation
 * (so the local tet behind it lies inside the hole). One hash of the star
 * faces, one scan of the local tets. */
static int mark_hole_boundary(dl_tri *t, int32_t v)
{
    enum { HCAP = 4096 };
    dl_tri *L = t->local;
    int32_t nst = t->star.n;
    if (nst > HCAP / 4)
        return DL_EGEOM;
    if (L->ns > t->bmark_cap) {
        int32_t *b = realloc(t->bmark, (size_t)L->ns * 4 * sizeof *b);
        if (b == NULL)
            return DL_ENOMEM;
        t->bmark = b;
        t->bmark_cap = L->ns;
    }
    memset(t->bmark, 0, (size_t)L->ns * 4 * sizeof *t->bmark);
    uint32_t hkey[HCAP];
    int32_t hval[HCAP];
    int32_t f[HCAP / 4][3];
    uint32_t mask = 1;
    while (mask < 4 * (uint32_t)nst)
        mask <<= 1;
    mask -= 1;
    memset(hkey, 0, (mask + 1) * sizeof *hkey);
    for (int32_t k = 0; k < nst; k++) {
        const int32_t *sv = t->tet + 4 * (size_t)t->star.a[k];
        int i = 0;
        while (sv[i] != v)
            i++;
        for (int j = 0; j < 3; j++)
            f[k][j] = local_id(t, sv[DL_FACE[i][j]]);
        uint32_t key = face_key(f[k][0], f[k][1], f[k][2]);
        uint32_t h = (key * 2654435761u >> 8) & mask;
        while (hkey[h] != 0)
            h = (h + 1) & mask;
        hkey[h] = key;
        hval[h] = k;
    }
    stamps(L, 2); /* L->stamp is now a mark no local tet holds */
    t->inset.n = 0;
    int32_t found = 0;
    for (int32_t ls = 0; ls < L->ns; ls++) {
        const int32_t *lv = L->tet + 4 * (size_t)ls;
        if (lv[0] == DL_DEAD)
            continue;
        for (int i = 0; i < 4; i++) {
            uint32_t key = face_key(lv[DL_FACE[i][0]], lv[DL_FACE[i][1]],
                                    lv[DL_FACE[i][2]]);
            uint32_t h = (key * 2654435761u >> 8) & mask;
            while (hkey[h] != 0 && hkey[h] != key)
                h = (h + 1) & mask;
            if (hkey[h] == 0 || !face_is(L, ls, i, f[hval[h]]))
                continue;
            int32_t k = hval[h], s = t->star.a[k], j = 0;
            while (t->tet[4 * (size_t)s + j] != v)
                j++;
            t->bmark[4 * ls + i] = t->nbr[4 * (size_t)s + j] + 1;
            found++;
            if (L->mark[ls] != L->stamp) {
                L->mark[ls] = L->stamp;
                if (ivec_push(&t->inset, ls) != DL_OK)
                    return DL_ENOMEM;
            }
        }
    }
    return found == nst ? DL_OK : DL_EINTERNAL;
}

static int flood_hole(dl_tri *t)
{
    dl_tri *L = t->local;
    for (int32_t k = 0; k < t->inset.n; k++) {
        int32_t s = t->inset.a[k];
        for (int i = 0; i < 4; i++) {
            if (t->bmark[4 * s + i])
                continue;
            int32_t m = L->nbr[4 * (size_t)s + i] >> 2;
            if (L->mark[m] == L->stamp)
                continue;
            L->mark[m] = L->stamp;
            if (ivec_push(&t->inset, m) != DL_OK)
                return DL_ENOMEM;
        }
    }
    return DL_OK;
}

/* Copies the flooded local tets into t. While gluing, L->mark[s] holds
 * the index of local tet s in t->inset (and so of its copy in t->fresh). */
static int glue_hole(dl_tri *t)
{
    dl_tri *L = t->local;
    t->fresh.n = 0;
    for (int32_t k = 0; k < t->inset.n; k++) {
        const int32_t *lv = L->tet + 4 * (size_t)t->inset.a[k];
        int32_t g[4], s;
        for (int i = 0; i < 4; i++)
            g[i] = lv[i] == DL_VINF ? DL_VINF : t->link.a[lv[i]];
        int rc = tet_new(t, g[0], g[1], g[2], g[3], &s);
        if (rc != DL_OK || (rc = ivec_push(&t->fresh, s)) != DL_OK)
            return rc;
        L->mark[t->inset.a[k]] = (uint32_t)k; /* local slot -> fresh index */
    }
    for (int32_t k = 0; k < t->inset.n; k++) {
        int32_t ls = t->inset.a[k], s = t->fresh.a[k];
        for (int i = 0; i < 4; i++) {
            int32_t b = t->bmark[4 * ls + i];
            if (b) {
                if (link2(t, 4 * s + i, b - 1) != DL_OK)
                    return DL_ENOMEM;
            } else {
                int32_t ln = L->nbr[4 * (size_t)ls + i];
                uint32_t idx = L->mark[ln >> 2];
                if (idx >= (uint32_t)t->inset.n ||
                    t->inset.a[idx] != ln >> 2)
                    return DL_EINTERNAL; /* the fill leaked out */
                int32_t gs = t->fresh.a[idx];
                t->nbr[4 * (size_t)s + i] = 4 * gs + (ln & 3);
            }
        }
    }
    stamps(L, 2); /* the marks were overwritten by indices */
    return DL_OK;
}

/* Removes v from the triangulation; *hint receives a tet near it.
 * DL_EGEOM, with nothing changed, when the link cannot be triangulated. */
static int remove_vertex(dl_tri *t, int32_t v, int32_t *hint)
{
    int rc;
    if ((rc = collect_star(t, v)) != DL_OK ||
        (rc = collect_link(t, v)) != DL_OK)
        return rc;
    if (t->local == NULL && (t->local = dl_tri_new(NULL)) == NULL)
        return DL_ENOMEM;
    /* The link's points, copied in link order, are triangulated alone:
     * build_ordered copies them into L, so they go through a buffer of our
     * own (L's array would be copied onto itself). */
    dl_tri *L = t->local;
    int32_t n = t->link.n;
    if (n < 4 || n > 1024)
        return DL_EGEOM;
    double stackbuf[3 * 256];
    double *src = n <= 256 ? stackbuf : malloc((size_t)n * 3 * sizeof *src);
    if (src == NULL)
        return DL_ENOMEM;
    int32_t order[1024];
    for (int32_t j = 0; j < n; j++) {
        memcpy(src + 3 * j, P(t, t->link.a[j]), 3 * sizeof(double));
        order[j] = j;
    }
    rc = build_ordered(L, src, n, order, 1);
    if (src != stackbuf)
        free(src);
    if (rc != DL_OK)
        return rc == DL_ENOMEM ? rc : DL_EGEOM;
    if ((rc = mark_hole_boundary(t, v)) != DL_OK ||
        (rc = flood_hole(t)) != DL_OK)
        return rc;
    if ((rc = glue_hole(t)) != DL_OK)
        return rc;
    for (int32_t k = 0; k < t->star.n; k++)
        if ((rc = tet_kill(t, t->star.a[k])) != DL_OK)
            return rc;
    for (int32_t k = 0; k < t->fresh.n; k++)
        set_vtet(t, t->fresh.a[k]);
    t->vtet[v] = -1;
    *hint = t->fresh.n ? t->fresh.a[0] : t->last;
    t->last = *hint;
    return DL_OK;
}

static int log_point(dl_tri *t, int32_t v)
{
    if (!t->in_tx)
        return DL_OK;
    int32_t k = t->tx_pid.n;
    if (k + 1 > t->tx_pcap) {
        int32_t cap = t->tx_pcap ? 2 * t->tx_pcap : 16;
        double *a = realloc(t->tx_pxyz, (size_t)cap * 3 * sizeof *a);
        if (a == NULL)
            return DL_ENOMEM;
        t->tx_pxyz = a;
        t->tx_pcap = cap;
    }
    memcpy(t->tx_pxyz + 3 * k, P(t, v), 3 * sizeof(double));
    return ivec_push(&t->tx_pid, v);
}

static int kernel_error(int rc, int32_t v, const char *what, dl_err *err)
{
    switch (rc) {
    case DL_OK: return DL_OK;
    case DL_ENOMEM: return oom(err);
    case DL_EGEOM:
        return dl_err_set(err, rc, "vertex %d cannot be %s: degenerate "
                          "configuration", (int)v, what);
    default:
        return dl_err_set(err, rc, "internal error: vertex %d could not be "
                          "%s", (int)v, what);
    }
}

int dl_tri_remove(dl_tri *t, int32_t v, int32_t *hint, dl_err *err)
{
    return kernel_error(remove_vertex(t, v, hint), v, "removed", err);
}

int dl_tri_insert(dl_tri *t, int32_t v, const double p[3], int32_t hint,
                  dl_err *err)
{
    int rc = log_point(t, v);
    if (rc == DL_OK) {
        set_point(t, v, p);
        rc = insert_vertex(t, v, hint);
    }
    return kernel_error(rc, v, "inserted", err);
}

int dl_tri_move(dl_tri *t, int32_t v, const double p[3], dl_err *err)
{
    int32_t hint;
    int rc = dl_tri_remove(t, v, &hint, err);
    return rc == DL_OK ? dl_tri_insert(t, v, p, hint, err) : rc;
}

/* ---------- replaying a change ---------- */

enum { TUPLE_FREE = INT32_MIN };

/* v holds n copies of x. */
static int ivec_fill(ivec *v, int32_t n, int32_t x)
{
    if (ivec_reserve(v, n) != DL_OK)
        return DL_ENOMEM;
    for (int32_t i = 0; i < n; i++)
        v->a[i] = x;
    v->n = n;
    return DL_OK;
}

/* Empties the tuple table, with room for n entries at half load; returns
 * its mask, or 0 when out of memory. */
static uint32_t tuples_reset(dl_tri *t, int32_t n)
{
    int32_t size = 64;
    while (size < 2 * n)
        size *= 2;
    if (size > t->tcap) {
        tuple *a = realloc(t->tup, (size_t)size * sizeof *a);
        if (a == NULL)
            return 0;
        t->tup = a;
        t->tcap = size;
    }
    for (int32_t i = 0; i < size; i++)
        t->tup[i].val = TUPLE_FREE;
    return (uint32_t)size - 1;
}

/* The entry of v in the table: the one holding v, or the free one where v
 * goes (val TUPLE_FREE). */
static tuple *tuple_at(dl_tri *t, uint32_t mask, const int32_t v[4])
{
    uint64_t h = (uint32_t)v[0];
    for (int i = 1; i < 4; i++)
        h = (h ^ (uint32_t)v[i]) * 0x9E3779B97F4A7C15ull;
    for (uint32_t k = (uint32_t)(h >> 40) & mask;; k = (k + 1) & mask) {
        tuple *e = &t->tup[k];
        if (e->val == TUPLE_FREE || memcmp(e->v, v, sizeof e->v) == 0)
            return e;
    }
}

static void order2(int32_t *x, int32_t *y)
{
    int32_t lo = *x < *y ? *x : *y, hi = *x < *y ? *y : *x;
    *x = lo;
    *y = hi;
}

/* Sorting networks on locals: the removals and the repair name every tet
 * and face they look up this way, and an insertion sort in v itself
 * stalled on reloading the pairs it had just stored, on branches that were
 * coin flips. */
void dl_tri_sort_tet(int32_t v[4])
{
    int32_t a = v[0], b = v[1], c = v[2], d = v[3];
    order2(&a, &b);
    order2(&c, &d);
    order2(&a, &c);
    order2(&b, &d);
    order2(&b, &c);
    v[0] = a;
    v[1] = b;
    v[2] = c;
    v[3] = d;
}

void dl_tri_sort_face(int32_t v[3])
{
    int32_t a = v[0], b = v[1], c = v[2];
    order2(&a, &b);
    order2(&b, &c);
    order2(&a, &b);
    v[0] = a;
    v[1] = b;
    v[2] = c;
}

/* Marks s visited (stamp st); when its vertices are one of the tuples,
 * records it as that tuple's slot and queues it (t->cav has room for
 * every tuple). Returns 1 if it was. */
static int visit(dl_tri *t, uint32_t mask, uint32_t st, int32_t s)
{
    if (s < 0 || t->mark[s] == st || t->tet[4 * (size_t)s] == DL_DEAD)
        return 0;
    t->mark[s] = st;
    int32_t v[4];
    memcpy(v, t->tet + 4 * (size_t)s, sizeof v);
    dl_tri_sort_tet(v);
    tuple *e = tuple_at(t, mask, v);
    if (e->val == TUPLE_FREE || t->rslot.a[e->val] >= 0)
        return 0;
    t->rslot.a[e->val] = s;
    t->cav.a[t->cav.n++] = s;
    return 1;
}

/* A tet the flood did not reach (cut off from the seeds' stars): searched
 * in the star of its largest vertex, which is never DL_VINF. */
static int32_t star_search(dl_tri *t, const int32_t v[4])
{
    if (collect_star(t, v[3]) != DL_OK)
        return -1;
    for (int32_t k = 0; k < t->star.n; k++) {
        int32_t u[4];
        memcpy(u, t->tet + 4 * (size_t)t->star.a[k], sizeof u);
        dl_tri_sort_tet(u);
        if (memcmp(u, v, sizeof u) == 0)
            return t->star.a[k];
    }
    return -1;
}

/* The slots of the nk tets to kill, into t->rslot, by a flood from the
 * seeds' tets through tets of the set. */
static int find_tuples(dl_tri *t, int32_t nk, const int32_t *kill,
                       int nseed, const int32_t *seeds)
{
    uint32_t mask = tuples_reset(t, nk);
    if (mask == 0 || ivec_reserve(&t->cav, nk) != DL_OK ||
        ivec_fill(&t->rslot, nk, -1) != DL_OK)
        return DL_ENOMEM;
    for (int32_t k = 0; k < nk; k++) {
        tuple *e = tuple_at(t, mask, kill + 4 * (size_t)k);
        if (e->val != TUPLE_FREE)
            return DL_EINTERNAL; /* named twice */
        memcpy(e->v, kill + 4 * (size_t)k, sizeof e->v);
        e->val = k;
    }
    uint32_t st = stamps(t, 1);
    int32_t found = 0, next = 0;
    t->cav.n = 0;
    for (int k = 0; k < nseed; k++)
        if (seeds[k] >= 0 && seeds[k] < t->np)
            found += visit(t, mask, st, t->vtet[seeds[k]]);
    for (;;) {
        for (; next < t->cav.n; next++)
            for (int i = 0; i < 4; i++)
                found += visit(t, mask, st,
                               t->nbr[4 * (size_t)t->cav.a[next] + i] >> 2);
        if (found == nk)
            return DL_OK;
        int32_t k = 0;
        while (t->rslot.a[k] >= 0)
            k++;
        int32_t s = star_search(t, kill + 4 * (size_t)k);
        if (s < 0 || t->mark[s] == st)
            return DL_EINTERNAL; /* not a tet here */
        found += visit(t, mask, st, s);
    }
}

/* Pairs every face of the new tets with its partner, into t->rmatch: a
 * boundary face of the killed tets (its outside, 4s+i >= 0) or another new
 * face (-2 - (4k+j)). Faces are tagged in v[3]: 0 waiting on the boundary,
 * 1 waiting among the new tets, 2 paired. */
static int match_faces(dl_tri *t, int32_t nc, const int32_t *make)
{
    int32_t nk = t->rslot.n, nbnd = 0;
    uint32_t mask = tuples_reset(t, 4 * (nk + nc));
    if (mask == 0 || ivec_fill(&t->rmatch, 4 * nc, -1) != DL_OK)
        return DL_ENOMEM;
    uint32_t in = stamps(t, 1);
    for (int32_t k = 0; k < nk; k++)
        t->mark[t->rslot.a[k]] = in;
    for (int32_t k = 0; k < nk; k++) {
        int32_t s = t->rslot.a[k];
        for (int i = 0; i < 4; i++) {
            int32_t o = t->nbr[4 * (size_t)s + i];
            if (t->mark[o >> 2] == in)
                continue;
            int32_t f[4];
            for (int j = 0; j < 3; j++)
                f[j] = t->tet[4 * (size_t)s + DL_FACE[i][j]];
            dl_tri_sort_face(f);
            f[3] = 0;
            tuple *e = tuple_at(t, mask, f);
            memcpy(e->v, f, sizeof f);
            e->val = o;
            nbnd++;
        }
    }
    for (int32_t k = 0; k < 4 * nc; k++) {
        int32_t f[4], w = -1;
        for (int j = 0; j < 3; j++)
            f[j] = make[4 * (k >> 2) + DL_FACE[k & 3][j]];
        dl_tri_sort_face(f);
        for (int tag = 0; tag < 2 && w < 0; tag++) {
            f[3] = tag;
            tuple *e = tuple_at(t, mask, f);
            if (e->val != TUPLE_FREE) {
                t->rmatch.a[k] = tag == 0 ? e->val : -2 - e->val;
                if (tag == 1)
                    t->rmatch.a[e->val] = -2 - k;
                nbnd -= tag == 0;
                e->v[3] = 2;
                w = k;
            }
        }
        if (w < 0) {
            f[3] = 1;
            tuple *e = tuple_at(t, mask, f);
            memcpy(e->v, f, sizeof f);
            e->val = k;
        }
    }
    for (int32_t k = 0; k < 4 * nc; k++)
        if (t->rmatch.a[k] == -1)
            return DL_EINTERNAL; /* a new face with no partner */
    return nbnd == 0 ? DL_OK : DL_EINTERNAL;
}

/* Is every face where a new tet meets the rest locally Delaunay here? The
 * new tets are Delaunay among themselves (where they were made, with the
 * same positions), and the rest is: so then the whole is. A move made on
 * the other copy in a tet no zone guards (the hull's, the outer copies')
 * can break that; the change must then be made again here. */
static int holds_here(const dl_tri *t, const int32_t *make, int32_t nc)
{
    for (int32_t k = 0; k < 4 * nc; k++) {
        int32_t o = t->rmatch.a[k];
        if (o < 0)
            continue;
        int32_t apex_o = t->tet[o], apex_n = make[k];
        if (apex_o != DL_VINF
                ? conflicts(t, make + 4 * (size_t)(k >> 2), P(t, apex_o))
                : conflicts(t, t->tet + 4 * (size_t)(o >> 2), P(t, apex_n)))
            return 0;
    }
    return 1;
}

int dl_tri_replace(dl_tri *t, int32_t nk, const int32_t *kill, int32_t nc,
                   const int32_t *make, int nseed, const int32_t *seeds,
                   int32_t *out)
{
    if (nk < 1 || nc < 1)
        return DL_EINTERNAL;
    int rc = find_tuples(t, nk, kill, nseed, seeds);
    if (rc == DL_OK)
        rc = match_faces(t, nc, make);
    if (rc == DL_OK && !holds_here(t, make, nc))
        rc = DL_EGEOM;
    if (rc == DL_OK)
        rc = grow_tets(t, t->ns + nc);
    for (int32_t k = 0; rc == DL_OK && k < nk; k++)
        rc = tet_kill(t, t->rslot.a[k]);
    for (int32_t k = 0; rc == DL_OK && k < nc; k++) {
        const int32_t *v = make + 4 * (size_t)k;
        rc = tet_new(t, v[0], v[1], v[2], v[3], &out[k]);
    }
    for (int32_t k = 0; rc == DL_OK && k < 4 * nc; k++) {
        int32_t m = t->rmatch.a[k], f = 4 * out[k >> 2] + (k & 3);
        if (m >= 0)
            rc = link2(t, f, m);
        else if (-2 - m > k)
            rc = link2(t, f, 4 * out[(-2 - m) >> 2] + ((-2 - m) & 3));
    }
    if (rc != DL_OK)
        return rc;
    for (int32_t k = 0; k < nc; k++)
        set_vtet(t, out[k]);
    t->last = out[0];
    return DL_OK;
}

int dl_tri_place(dl_tri *t, int32_t v, const double p[3])
{
    int rc = log_point(t, v);
    if (rc == DL_OK)
        set_point(t, v, p);
    return rc;
}

/* ---------- checking ---------- */

static int same_face(const dl_tri *t, int32_t s, int i, int32_t m, int j)
{
    const int32_t *a = t->tet + 4 * (size_t)s, *b = t->tet + 4 * (size_t)m;
    int32_t f[3] = {a[DL_FACE[i][0]], a[DL_FACE[i][2]], a[DL_FACE[i][1]]};
    int32_t g[3] = {b[DL_FACE[j][0]], b[DL_FACE[j][1]], b[DL_FACE[j][2]]};
    for (int r = 0; r < 3; r++)
        if (g[r] == f[0] && g[(r + 1) % 3] == f[1] && g[(r + 2) % 3] == f[2])
            return 1;
    return 0;
}

static int check_tet(const dl_tri *t, int32_t s, int full, dl_err *err)
{
    const int32_t *v = t->tet + 4 * (size_t)s;
    int k = inf_pos(v);
    for (int i = 0; i < 4; i++)
        if (v[i] != DL_VINF && (v[i] < 0 || v[i] >= t->np))
            return dl_err_set(err, DL_EINTERNAL, "tet %d: bad vertex %d",
                              (int)s, (int)v[i]);
    if (k < 0 && dl_orient3d(P(t, v[0]), P(t, v[1]), P(t, v[2]),
                             P(t, v[3])) <= 0)
        return dl_err_set(err, DL_EINTERNAL, "tet %d not positive", (int)s);
    for (int i = 0; i < 4; i++) {
        int32_t f = t->nbr[4 * (size_t)s + i], m = f >> 2;
        if (m < 0 || m >= t->ns || t->tet[4 * (size_t)m] == DL_DEAD ||
            t->nbr[f] != 4 * s + i || !same_face(t, s, i, m, f & 3))
            return dl_err_set(err, DL_EINTERNAL,
                              "tet %d face %d: bad neighbour", (int)s, i);
        int32_t w = t->tet[(size_t)f];
        if (full && k < 0 && w != DL_VINF &&
            dl_insphere_sos(P(t, v[0]), P(t, v[1]), P(t, v[2]), P(t, v[3]),
                            P(t, w)) > 0)
            return dl_err_set(err, DL_EINTERNAL,
                              "tet %d face %d: not locally Delaunay", (int)s,
                              i);
    }
    return DL_OK;
}

int dl_tri_check(const dl_tri *t, int full, dl_err *err)
{
    for (int32_t s = 0; s < t->ns; s++) {
        if (t->tet[4 * (size_t)s] == DL_DEAD)
            continue;
        int rc = check_tet(t, s, full, err);
        if (rc != DL_OK)
            return rc;
    }
    for (int32_t v = 0; v < t->np; v++) {
        int32_t s = t->vtet[v];
        if (s < 0)
            continue;
        const int32_t *tv = t->tet + 4 * (size_t)s;
        if (tv[0] == DL_DEAD ||
            (tv[0] != v && tv[1] != v && tv[2] != v && tv[3] != v))
            return dl_err_set(err, DL_EINTERNAL, "vertex %d: stale tet %d",
                              (int)v, (int)s);
    }
    return DL_OK;
}

/* ---------- copies ---------- */

dl_tri *dl_tri_clone(const dl_tri *src, int threads, dl_err *err)
{
    if (src->in_tx) {
        dl_err_set(err, DL_EINTERNAL, "cloning a triangulation inside a "
                   "transaction");
        return NULL;
    }
    dl_tri *t = dl_tri_new(err);
    if (t == NULL)
        return NULL;
    if (reserve_points(t, src->np) != DL_OK ||
        grow_tets(t, src->ns) != DL_OK) {
        dl_tri_free(t);
        oom(err);
        return NULL;
    }
    size_t np = (size_t)src->np, ns = (size_t)src->ns;
    dl_parallel_copy(threads, t->xyz, src->xyz, np * 3 * sizeof *t->xyz);
    dl_parallel_copy(threads, t->vtet, src->vtet, np * sizeof *t->vtet);
    dl_parallel_copy(threads, t->tet, src->tet, ns * 4 * sizeof *t->tet);
    dl_parallel_copy(threads, t->nbr, src->nbr, ns * 4 * sizeof *t->nbr);
    dl_parallel_copy(threads, t->mark, src->mark, ns * sizeof *t->mark);
    dl_parallel_copy(threads, t->born, src->born, ns * sizeof *t->born);
    t->np = src->np;
    t->ns = src->ns;
    t->tx_id = src->tx_id;
    t->stamp = src->stamp;
    t->free_head = src->free_head;
    t->last = src->last;
    t->rng = src->rng;
    return t;
}

