/* gen.c: deterministic test point sets (gen.h). Each call owns one PRNG
 * (xoshiro256** seeded through splitmix64) consumed in a fixed order, and
 * only plain IEEE double operations touch the points, so they depend on the
 * arguments alone, never on the machine or threads.
 * Poisson-disk sets are made by dart throwing on a background grid, refined
 * as in Ebeida et al. 2011 ("Efficient maximal Poisson-disk sampling"):
 * darts go only into cells that may still take a point; after each phase
 * those cells are split in eight and the children whose corners all lie in
 * some disk are dropped. No two points are closer than r, and every point of
 * the cube ends within about 1.1 r of the set (near-maximal), in O(n). */
#include "gen.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int dl_gen_kind_parse(const char *name, dl_gen_kind *kind, dl_err *err)
{
    static const char *names[] = { "grid", "jittered", "poisson", "uniform",
                                   "box" };
    static const dl_gen_kind kinds[] = { DL_GEN_GRID, DL_GEN_JITTERED,
                                         DL_GEN_POISSON, DL_GEN_UNIFORM,
                                         DL_GEN_BOX };
    if (name == NULL)
        return dl_err_set(err, DL_EINPUT, "generator: missing name");
    for (int i = 0; i < 5; i++)
        if (strcmp(name, names[i]) == 0) {
            *kind = kinds[i];
            return DL_OK;
        }
    return dl_err_set(err, DL_EINPUT, "generator '%.64s': unknown (expected "
                      "grid, jittered, poisson, uniform or box)", name);
}

/* ---- PRNG ---------------------------------------------------------- */

typedef struct rng {
    uint64_t s[4];
} rng;

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static void rng_seed(rng *r, uint64_t seed)
{
    for (int i = 0; i < 4; i++)
        r->s[i] = splitmix64(&seed);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t rng_next(rng *r)
{
    uint64_t *s = r->s;
    uint64_t out = rotl(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return out;
}

/* Uniform in [0, 1): the top 53 bits, exactly representable. */
static double rng_unit(rng *r)
{
    return (double)(rng_next(r) >> 11) * 0x1p-53;
}

/* Uniform in [0, n) by the multiply-shift map (bias < n / 2^64). */
static int64_t rng_below(rng *r, int64_t n)
{
    unsigned __int128 p = (unsigned __int128)rng_next(r) * (uint64_t)n;
    return (int64_t)(p >> 64);
}

/* x in [-1, 2) wrapped into [0, 1). A tiny negative x would round to 1.0
 * after +1; it is the same point of the torus as 0. Adding 0.0 turns -0.0
 * into +0.0. */
static double wrap01(double x)
{
    if (x < 0.0)
        x += 1.0;
    else if (x >= 1.0)
        x -= 1.0;
    if (x >= 1.0)
        x = 0.0;
    return x + 0.0;
}

/* ---- grid, jittered grid, uniform --------------------------------- */

/* The k with k^3 nearest to n (never a tie: k^3 + (k+1)^3 is odd). */
static int64_t nearest_cube_root(int64_t n)
{
    int64_t k = (int64_t)llround(cbrt((double)n));
    int64_t best = k < 1 ? 1 : k;
    for (int64_t c = k - 1; c <= k + 1; c++) {
        if (c < 1)
            continue;
        int64_t dc = c * c * c - n, db = best * best * best - n;
        if ((dc < 0 ? -dc : dc) < (db < 0 ? -db : db))
            best = c;
    }
    return best;
}

/* Grid points (i + 0.5) / k, x fastest; with jitter > 0 each coordinate
 * moves by jitter * (2u - 1) cells. For jitter <= 0.5 the bounded points
 * stay in [0, 1] exactly (rounding is monotone); periodic ones are wrapped. */
static void gen_grid(int64_t k, double jitter, int periodic, rng *r,
                     double *xyz)
{
    int64_t p = 0;
    double dk = (double)k;
    for (int64_t iz = 0; iz < k; iz++)
        for (int64_t iy = 0; iy < k; iy++)
            for (int64_t ix = 0; ix < k; ix++, p++) {
                int64_t idx[3] = { ix, iy, iz };
                for (int j = 0; j < 3; j++) {
                    double c = (double)idx[j] + 0.5;
                    if (jitter > 0.0)
                        c += jitter * (2.0 * rng_unit(r) - 1.0);
                    double x = c / dk;
                    if (periodic)
                        x = wrap01(x);
                    else
                        x = x < 0.0 ? 0.0 : x > 1.0 ? 1.0 : x;
                    xyz[3 * p + j] = x;
                }
            }
}

static void gen_uniform(int64_t n, rng *r, double *xyz)
{
    for (int64_t i = 0; i < 3 * n; i++)
        xyz[i] = rng_unit(r);
}

/* ---- Poisson-disk -------------------------------------------------- */

/* Layout: a grid of g^3 cells of side h = 1/g <= r / sqrt(3) (a cell holds
 * at most one point), grouped in tiles of PDS_TILE^3 cells. Darts of one
 * round go tile by tile, in random order inside a tile; tiles of one of the
 * 8 colours (tile coordinates mod 2) are more than r apart, so the order
 * among them changes nothing and memory order keeps the work in cache (with
 * an odd number of tiles, a periodic grid has two same-colour tiles side by
 * side, which only makes their order matter). The colours are shuffled
 * every round and each level takes several rounds, so no tile runs far
 * ahead of its neighbours. */
#define PDS_LEVELS 4      /* refinements after the first phase */
#define PDS_ROUNDS 2      /* rounds per level */
#define PDS_TILE 16       /* cells per tile and axis */
#define PDS_EMPTY (-1)    /* cell without a point, not known covered */
#define PDS_COVERED (-2)  /* cell without a point, inside one disk */
#define PDS_BITS 21       /* bits per axis of a packed sub-cell */
#define PDS_MAXNB 3       /* ceil(r g) <= ceil(sqrt(3) + r) <= 3 */
#define PDS_MAXOFF 343    /* (2 PDS_MAXNB + 1)^3 */

typedef struct pds {
    int periodic;
    int64_t g;            /* cells per axis */
    int64_t nt;           /* tiles per axis */
    int nb;               /* neighbour reach in cells: ceil(r g) */
    double r, r2;
    int32_t *cell;        /* g^3: point index, PDS_EMPTY or PDS_COVERED */
    double *xyz;          /* 3 * cap output coordinates */
    int32_t np, cap;      /* points placed, points wanted */
    int lev;              /* current level: sub-cells of side h / 2^lev */
    uint64_t *act;        /* active sub-cells (X | Y << 21 | Z << 42),
                             grouped by tile; NULL at level 0, where every
                             cell is active */
    int64_t nact;
    int64_t *tstart;      /* nt^3 + 1: tile t owns act[tstart[t] ..] */
    double *near;         /* images of the points near cell near_cell */
    int64_t nnear, near_cell;
    double *sel;          /* the part of near that can reach one box */
    uint64_t *probe;      /* level 0: bit set when the lattice point of
                             step h/2 lies within r of a point; pg^3 bits */
    int64_t pg;           /* probes per axis: 2g (periodic), 2g + 1 */
    int noff;             /* cell offsets that can hold a point within r */
    int64_t off[PDS_MAXOFF];
    rng rng;
} pds;

static void probes_mark(pds *s, const double *x);

/* The cells within reach nb of c along one axis: wrapped index and the
 * shift (in units of the box) that carries a point of that cell to its
 * image next to c. Bounded grids drop the cells outside. */
typedef struct axis {
    int n;
    int64_t idx[2 * PDS_MAXNB + 1];
    double shift[2 * PDS_MAXNB + 1];
} axis;

static void axis_near(const pds *s, int64_t c, int reach, axis *a)
{
    a->n = 0;
    for (int64_t d = -reach; d <= reach; d++) {
        int64_t u = c + d, w = u;
        if (!s->periodic && (u < 0 || u >= s->g))
            continue;
        while (w < 0)
            w += s->g;
        while (w >= s->g)
            w -= s->g;
        a->idx[a->n] = w;
        a->shift[a->n] = (double)((u - w) / s->g);
        a->n++;
    }
}

static int64_t cell_index(const pds *s, const int64_t c[3])
{
    return (c[2] * s->g + c[1]) * s->g + c[0];
}

static double torus_d2(const double *a, const double *b)
{
    double s = 0.0;
    for (int j = 0; j < 3; j++) {
        double d = a[j] - b[j];
        if (d > 0.5)
            d -= 1.0;
        else if (d < -0.5)
            d += 1.0;
        s += d * d;
    }
    return s;
}

static double plain_d2(const double *a, const double *b)
{
    double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return x * x + y * y + z * z;
}

/* Squared distance from x to the farthest point of the box lo + [0, w]^3:
 * below r^2, the whole box lies inside the disk of x. */
static double far_d2(const double *x, const double *lo, double w)
{
    double s = 0.0;
    for (int j = 0; j < 3; j++) {
        double a = fabs(x[j] - lo[j]), b = fabs(x[j] - lo[j] - w);
        double m = a > b ? a : b;
        s += m * m;
    }
    return s;
}

typedef struct offkey {
    int64_t key, off;
} offkey;

static int offkey_cmp(const void *a, const void *b)
{
    const offkey *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return (x->off > y->off) - (x->off < y->off);
}

/* Offsets of the cells that can hold a point within r of a point of the
 * centre cell (gap below r), nearest first so that conflicts show early. */
static void pds_offsets(pds *s)
{
    offkey k[PDS_MAXOFF];
    double rg2 = s->r * (double)s->g * s->r * (double)s->g;
    int n = 0;
    for (int dz = -s->nb; dz <= s->nb; dz++)
        for (int dy = -s->nb; dy <= s->nb; dy++)
            for (int dx = -s->nb; dx <= s->nb; dx++) {
                int gx = abs(dx) > 1 ? abs(dx) - 1 : 0;
                int gy = abs(dy) > 1 ? abs(dy) - 1 : 0;
                int gz = abs(dz) > 1 ? abs(dz) - 1 : 0;
                if ((double)(gx * gx + gy * gy + gz * gz) >= rg2)
                    continue;
                k[n].key = dx * dx + dy * dy + dz * dz;
                k[n].off = ((int64_t)dz * s->g + dy) * s->g + dx;
                n++;
            }
    qsort(k, (size_t)n, sizeof k[0], offkey_cmp);
    for (int i = 0; i < n; i++)
        s->off[i] = k[i].off;
    s->noff = n;
}

/* Does a placed point lie closer than r to x (distance on the torus when
 * periodic)? c is the cell of x. Away from the sides of the grid no cell
 * wraps, so plain distances over the sorted offsets suffice. */
static int pds_conflict(const pds *s, const double *x, const int64_t c[3])
{
    int64_t lo = s->nb, hi = s->g - s->nb;
    if (c[0] >= lo && c[0] < hi && c[1] >= lo && c[1] < hi && c[2] >= lo
        && c[2] < hi) {
        const int32_t *base = s->cell + cell_index(s, c);
        for (int k = 0; k < s->noff; k++) {
            int32_t p = base[s->off[k]];
            if (p >= 0 && plain_d2(x, s->xyz + 3 * (int64_t)p) < s->r2)
                return 1;
        }
        return 0;
    }
    axis ax[3];
    for (int j = 0; j < 3; j++)
        axis_near(s, c[j], s->nb, &ax[j]);
    for (int iz = 0; iz < ax[2].n; iz++)
        for (int iy = 0; iy < ax[1].n; iy++) {
            const int32_t *row = s->cell
                + (ax[2].idx[iz] * s->g + ax[1].idx[iy]) * s->g;
            for (int ix = 0; ix < ax[0].n; ix++) {
                int32_t p = row[ax[0].idx[ix]];
                if (p < 0)
                    continue;
                const double *y = s->xyz + 3 * (int64_t)p;
                double d2 = s->periodic ? torus_d2(x, y) : plain_d2(x, y);
                if (d2 < s->r2)
                    return 1;
            }
        }
    return 0;
}

/* Places x in cell c and marks the empty cells around that its disk
 * covers, so that later darts there fail at once. Only the 27 cells next
 * to c can be inside: one two steps away along an axis has its far side at
 * least 2h away on that axis and h/2 on the others, and 4.5 h^2 > r^2
 * whenever r g < 2.1 (all but tiny n; a missed mark only costs time). */
static void pds_place(pds *s, const double *x, const int64_t c[3])
{
    s->cell[cell_index(s, c)] = s->np;
    memcpy(s->xyz + 3 * (int64_t)s->np, x, 3 * sizeof *x);
    s->np++;
    s->near_cell = -1;
    if (s->probe != NULL)
        probes_mark(s, x);
    axis ax[3];
    for (int j = 0; j < 3; j++)
        axis_near(s, c[j], 1, &ax[j]);
    double h = 1.0 / (double)s->g;
    for (int iz = 0; iz < ax[2].n; iz++)
        for (int iy = 0; iy < ax[1].n; iy++)
            for (int ix = 0; ix < ax[0].n; ix++) {
                int64_t idx = (ax[2].idx[iz] * s->g + ax[1].idx[iy]) * s->g
                              + ax[0].idx[ix];
                if (s->cell[idx] != PDS_EMPTY)
                    continue;
                /* the image of the cell next to x */
                double lo[3] = {
                    (double)ax[0].idx[ix] * h + ax[0].shift[ix],
                    (double)ax[1].idx[iy] * h + ax[1].shift[iy],
                    (double)ax[2].idx[iz] * h + ax[2].shift[iz] };
                if (far_d2(x, lo, h) < s->r2)
                    s->cell[idx] = PDS_COVERED;
            }
}

/* Images, next to cell c, of the points near it, into s->near (kept until
 * the next point is placed); returns their number. */
static int64_t pds_gather(pds *s, const int64_t c[3])
{
    if (s->near_cell == cell_index(s, c))
        return s->nnear;
    axis ax[3];
    for (int j = 0; j < 3; j++)
        axis_near(s, c[j], s->nb, &ax[j]);
    int64_t n = 0;
    for (int iz = 0; iz < ax[2].n; iz++)
        for (int iy = 0; iy < ax[1].n; iy++)
            for (int ix = 0; ix < ax[0].n; ix++) {
                int32_t p = s->cell[(ax[2].idx[iz] * s->g + ax[1].idx[iy])
                                    * s->g + ax[0].idx[ix]];
                if (p < 0)
                    continue;
                const double *y = s->xyz + 3 * (int64_t)p;
                double *o = s->near + 3 * n++;
                o[0] = y[0] + ax[0].shift[ix];
                o[1] = y[1] + ax[1].shift[iy];
                o[2] = y[2] + ax[2].shift[iz];
            }
    s->near_cell = cell_index(s, c);
    s->nnear = n;
    return n;
}

static void unpack(uint64_t key, int64_t sc[3])
{
    uint64_t mask = (1ULL << PDS_BITS) - 1;
    for (int j = 0; j < 3; j++)
        sc[j] = (int64_t)((key >> (PDS_BITS * j)) & mask);
}

static uint64_t pack(const int64_t sc[3])
{
    return (uint64_t)sc[0] | (uint64_t)sc[1] << PDS_BITS
           | (uint64_t)sc[2] << (2 * PDS_BITS);
}

/* Cell ranges [lo, hi) of tile t, per axis. */
static void tile_range(const pds *s, const int64_t t[3], int64_t lo[3],
                       int64_t hi[3])
{
    for (int j = 0; j < 3; j++) {
        lo[j] = t[j] * PDS_TILE;
        hi[j] = lo[j] + PDS_TILE < s->g ? lo[j] + PDS_TILE : s->g;
    }
}

static int64_t tile_id(const pds *s, const int64_t t[3])
{
    return (t[2] * s->nt + t[1]) * s->nt + t[0];
}

/* Number of active sub-cells of tile t. */
static int64_t tile_count(const pds *s, const int64_t t[3])
{
    if (s->act != NULL) {
        int64_t id = tile_id(s, t);
        return s->tstart[id + 1] - s->tstart[id];
    }
    int64_t lo[3], hi[3];
    tile_range(s, t, lo, hi);
    return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
}

/* One dart into a random active sub-cell of tile t (m of them). */
static void pds_dart(pds *s, const int64_t t[3], int64_t m)
{
    int64_t sc[3], c[3];
    if (s->act != NULL) {
        unpack(s->act[s->tstart[tile_id(s, t)] + rng_below(&s->rng, m)], sc);
    } else {
        int64_t lo[3], hi[3];
        tile_range(s, t, lo, hi);
        for (int j = 0; j < 3; j++)
            sc[j] = lo[j] + rng_below(&s->rng, hi[j] - lo[j]);
    }
    double side = (double)(s->g << s->lev), x[3];
    for (int j = 0; j < 3; j++) {
        c[j] = sc[j] >> s->lev;
        x[j] = ((double)sc[j] + rng_unit(&s->rng)) / side;
        if (x[j] >= 1.0)
            x[j] = s->periodic ? 0x1.fffffffffffffp-1 : 1.0;
    }
    if (s->cell[cell_index(s, c)] != PDS_EMPTY)
        return;
    if (!pds_conflict(s, x, c))
        pds_place(s, x, c);
}

/* Round rd of the current level: every tile gets its share of darts, one
 * per active sub-cell over the PDS_ROUNDS rounds. */
static void pds_round(pds *s, int rd)
{
    int color[8];
    for (int i = 0; i < 8; i++)
        color[i] = i;
    for (int i = 7; i > 0; i--) {
        int k = (int)rng_below(&s->rng, i + 1), tmp = color[i];
        color[i] = color[k];
        color[k] = tmp;
    }
    for (int ci = 0; ci < 8; ci++) {
        int64_t t[3];
        for (t[2] = (color[ci] >> 2) & 1; t[2] < s->nt; t[2] += 2)
            for (t[1] = (color[ci] >> 1) & 1; t[1] < s->nt; t[1] += 2)
                for (t[0] = color[ci] & 1; t[0] < s->nt; t[0] += 2) {
                    int64_t m = tile_count(s, t);
                    int64_t nd = m * (rd + 1) / PDS_ROUNDS
                                 - m * rd / PDS_ROUNDS;
                    for (int64_t i = 0; i < nd && s->np < s->cap; i++)
                        pds_dart(s, t, m);
                }
    }
}

typedef struct actlist {
    uint64_t *key;
    int64_t n, cap;
} actlist;

static int act_push(actlist *a, uint64_t key)
{
    if (a->n == a->cap) {
        int64_t nc = a->cap ? 2 * a->cap : 4096;
        uint64_t *p = realloc(a->key, (size_t)nc * sizeof *p);
        if (p == NULL)
            return DL_ENOMEM;
        a->key = p;
        a->cap = nc;
    }
    a->key[a->n++] = key;
    return DL_OK;
}

/* The gathered points that can cover part of the box lo + [0, w]^3 (within
 * r of its centre plus half its diagonal), into s->sel; returns their
 * number. */
static int64_t select_near(pds *s, int64_t n, const double *lo, double w)
{
    double ctr[3] = { lo[0] + w / 2, lo[1] + w / 2, lo[2] + w / 2 };
    double reach = s->r + w * (sqrt(3.0) / 2), reach2 = reach * reach;
    int64_t m = 0;
    for (int64_t i = 0; i < n; i++) {
        const double *p = s->near + 3 * i;
        if (plain_d2(p, ctr) < reach2)
            memcpy(s->sel + 3 * m++, p, 3 * sizeof *p);
    }
    return m;
}

/* Bit i set when the lattice point i (x fastest) of the 3 x 3 x 3 lattice
 * of step w/2 over the box lo + [0, w]^3 lies within r of a point of
 * s->sel. */
static uint32_t lattice_covered(const pds *s, int64_t n, const double *lo,
                                double w)
{
    uint32_t bits = 0;
    for (int i = 0; i < 27; i++) {
        double q[3] = { lo[0] + (double)(i % 3) * (w / 2),
                        lo[1] + (double)(i / 3 % 3) * (w / 2),
                        lo[2] + (double)(i / 9) * (w / 2) };
        for (int64_t k = 0; k < n; k++)
            if (plain_d2(q, s->sel + 3 * k) < s->r2) {
                bits |= 1u << i;
                break;
            }
    }
    return bits;
}

/* Three probe bits from bit position b on (they may straddle words). */
static uint32_t probe3(const pds *s, int64_t b)
{
    uint64_t v = s->probe[b >> 6] >> (b & 63);
    if ((b & 63) > 61)
        v |= s->probe[(b >> 6) + 1] << (64 - (b & 63));
    return (uint32_t)(v & 7);
}

/* Probe bits of the 3 x 3 x 3 lattice of step h/2 whose corner is probe
 * q (same layout as lattice_covered), three bits per row. */
static uint32_t probe_bits(const pds *s, const int64_t q[3])
{
    uint32_t bits = 0;
    for (int r = 0; r < 9; r++) {
        int64_t y = q[1] + r % 3, z = q[2] + r / 3;
        y = y >= s->pg ? y - s->pg : y;
        z = z >= s->pg ? z - s->pg : z;
        int64_t row = (z * s->pg + y) * s->pg;
        if (q[0] + 2 < s->pg) {
            bits |= probe3(s, row + q[0]) << (3 * r);
            continue;
        }
        for (int i = 0; i < 3; i++) {
            int64_t x = q[0] + i;
            int64_t bit = row + (x >= s->pg ? x - s->pg : x);
            bits |= (uint32_t)((s->probe[bit >> 6] >> (bit & 63)) & 1)
                    << (3 * r + i);
        }
    }
    return bits;
}

/* Are the 8 probes q + {0,1}^3 all covered? */
static int corners_covered(const pds *s, const int64_t q[3])
{
    for (int k = 0; k < 8; k++) {
        int64_t p[3];
        for (int j = 0; j < 3; j++) {
            p[j] = q[j] + ((k >> j) & 1);
            p[j] = p[j] >= s->pg ? p[j] - s->pg : p[j];
        }
        int64_t bit = (p[2] * s->pg + p[1]) * s->pg + p[0];
        if (!((s->probe[bit >> 6] >> (bit & 63)) & 1))
            return 0;
    }
    return 1;
}

/* Pushes the children of sub-cell sc (level lev) that may still hold a
 * point: those with a corner outside every disk. A child whose corners are
 * all covered can only hide a void smaller than itself; dropping it lets
 * the final set miss some points (it is calibrated for that, see
 * poisson_radius) but keeps its covering radius close to r. */
static int refine_one(pds *s, const int64_t sc[3], actlist *out)
{
    int lev = s->lev;
    int64_t c[3] = { sc[0] >> lev, sc[1] >> lev, sc[2] >> lev };
    if (s->cell[cell_index(s, c)] != PDS_EMPTY)
        return DL_OK;
    uint32_t cov;
    if (lev == 0) {
        int64_t q[3] = { 2 * c[0], 2 * c[1], 2 * c[2] };
        cov = probe_bits(s, q);
    } else {
        /* the corners of a level-1 sub-cell are probes */
        if (lev == 1 && corners_covered(s, sc))
            return DL_OK;
        double w = 1.0 / (double)(s->g << lev);
        double lo[3] = { (double)sc[0] * w, (double)sc[1] * w,
                         (double)sc[2] * w };
        int64_t n = select_near(s, pds_gather(s, c), lo, w);
        cov = lattice_covered(s, n, lo, w);
    }
    for (int ch = 0; ch < 8; ch++) {
        int cx = ch & 1, cy = (ch >> 1) & 1, cz = (ch >> 2) & 1;
        /* the 8 lattice points of child 0 are bits 0,1,3,4,9,10,12,13 */
        uint32_t corners = 0x361Bu << (cx + 3 * cy + 9 * cz);
        if ((cov & corners) == corners)
            continue;
        int64_t q[3] = { 2 * sc[0] + cx, 2 * sc[1] + cy, 2 * sc[2] + cz };
        if (act_push(out, pack(q)) != DL_OK)
            return DL_ENOMEM;
    }
    return DL_OK;
}

static int64_t probe_wrap(const pds *s, int64_t i)
{
    return i < 0 ? i + s->pg : i >= s->pg ? i - s->pg : i;
}

/* Indices i with (i * step - x)^2 < rem (inv = 1 / step), clipped to the
 * grid when bounded. */
static void probe_run(const pds *s, double x, double rem, double inv,
                      int64_t *lo, int64_t *hi)
{
    double half = sqrt(rem);
    *lo = (int64_t)ceil((x - half) * inv);
    *hi = (int64_t)floor((x + half) * inv);
    if (!s->periodic) {
        *lo = *lo < 0 ? 0 : *lo;
        *hi = *hi > s->pg - 1 ? s->pg - 1 : *hi;
    }
}

/* Sets the bits of the probes within r of x. The candidate columns along
 * x and their squared distances are worked out once; each row keeps those
 * below what the row leaves of r^2. */
static void probes_mark(pds *s, const double *x)
{
    double step = 0.5 / (double)s->g, inv = 2.0 * (double)s->g;
    int64_t lo[3], hi[3], col[2 * PDS_MAXNB * 2 + 2];
    double dx2[2 * PDS_MAXNB * 2 + 2];
    for (int j = 0; j < 3; j++)
        probe_run(s, x[j], s->r2, inv, &lo[j], &hi[j]);
    int nx = 0;
    for (int64_t i = lo[0]; i <= hi[0] && nx < 2 * PDS_MAXNB * 2 + 2; i++) {
        double dx = (double)i * step - x[0];
        col[nx] = probe_wrap(s, i);
        dx2[nx++] = dx * dx;
    }
    for (int64_t k = lo[2]; k <= hi[2]; k++) {
        double dz = (double)k * step - x[2], remz = s->r2 - dz * dz;
        if (remz <= 0.0)
            continue;
        for (int64_t j = lo[1]; j <= hi[1]; j++) {
            double dy = (double)j * step - x[1], rem = remz - dy * dy;
            if (rem <= 0.0)
                continue;
            int64_t row = (probe_wrap(s, k) * s->pg + probe_wrap(s, j))
                          * s->pg;
            for (int i = 0; i < nx; i++)
                if (dx2[i] < rem) {
                    int64_t bit = row + col[i];
                    s->probe[bit >> 6] |= 1ULL << (bit & 63);
                }
        }
    }
}

/* Builds the probe bitset from the points placed so far; from then on
 * pds_place keeps it up to date. */
static int pds_probes(pds *s)
{
    int64_t nbit = s->pg * s->pg * s->pg;
    s->probe = calloc((size_t)((nbit + 63) >> 6), sizeof *s->probe);
    if (s->probe == NULL)
        return DL_ENOMEM;
    for (int32_t p = 0; p < s->np; p++)
        probes_mark(s, s->xyz + 3 * (int64_t)p);
    return DL_OK;
}

/* The active sub-cells of tile t, refined into out. */
static int refine_tile(pds *s, const int64_t t[3], actlist *out)
{
    if (s->act != NULL) {
        int64_t id = tile_id(s, t), sc[3];
        for (int64_t k = s->tstart[id]; k < s->tstart[id + 1]; k++) {
            unpack(s->act[k], sc);
            if (refine_one(s, sc, out) != DL_OK)
                return DL_ENOMEM;
        }
        return DL_OK;
    }
    int64_t lo[3], hi[3], sc[3];
    tile_range(s, t, lo, hi);
    for (sc[2] = lo[2]; sc[2] < hi[2]; sc[2]++)
        for (sc[1] = lo[1]; sc[1] < hi[1]; sc[1]++)
            for (sc[0] = lo[0]; sc[0] < hi[0]; sc[0]++)
                if (refine_one(s, sc, out) != DL_OK)
                    return DL_ENOMEM;
    return DL_OK;
}

/* Replaces the active list of level lev by that of level lev + 1, keeping
 * the grouping by tile (children follow their parent). tstart[id] is
 * overwritten only after tile id has been read. */
static int pds_refine(pds *s)
{
    actlist out = { NULL, 0, 0 };
    int64_t t[3], id = 0, prev = 0;
    for (t[2] = 0; t[2] < s->nt; t[2]++)
        for (t[1] = 0; t[1] < s->nt; t[1]++)
            for (t[0] = 0; t[0] < s->nt; t[0]++, id++) {
                if (refine_tile(s, t, &out) != DL_OK) {
                    free(out.key);
                    return DL_ENOMEM;
                }
                s->tstart[id] = prev;
                prev = out.n;
            }
    s->tstart[id] = out.n;
    free(s->act);
    s->act = out.key;
    s->nact = out.n;
    s->lev++;
    return DL_OK;
}

/* Disk radius for which the sampler ends with about n (1 + slack) points,
 * so that it stops at n; the slack grows for small n, whose counts vary
 * more. Measured on this sampler: a periodic set
 * holds PDS_RHO / r^3 points (a maximal random sequential packing holds
 * 0.73 / r^3; the corner test leaves some small voids, see refine_one); a
 * bounded cube adds points along its 6 faces and 12 edges, where disks stick
 * out. For bounded sets, x = 1/r solves rho x^3 + 6 b x^2 + 12 e x = n' by
 * Newton's method from the periodic value, which lies above the root; the
 * cubic is increasing and convex for x > 0, so the iterates decrease
 * monotonically to it and the loop stops when they no longer do. */
#define PDS_SLACK 0.015
#define PDS_RHO 0.619
#define PDS_FACE 0.22
#define PDS_EDGE 0.165

static double poisson_radius(int64_t n, int periodic)
{
    double target = (double)n * (1.0 + PDS_SLACK + 0.5 / sqrt((double)n));
    double x = cbrt(target / PDS_RHO);
    if (periodic)
        return 1.0 / x;
    for (int it = 0; it < 100; it++) {
        double f = ((PDS_RHO * x + 6 * PDS_FACE) * x + 12 * PDS_EDGE) * x
                   - target;
        double df = (3 * PDS_RHO * x + 12 * PDS_FACE) * x + 12 * PDS_EDGE;
        double nx = x - f / df;
        if (!(nx < x))
            break;
        x = nx;
    }
    return 1.0 / x;
}

static int pds_alloc(pds *s, int64_t n, int periodic, const rng *r)
{
    memset(s, 0, sizeof *s);
    s->periodic = periodic;
    s->r = poisson_radius(n, periodic);
    s->r2 = s->r * s->r;
    s->g = (int64_t)ceil(sqrt(3.0) / s->r);
    s->nt = (s->g + PDS_TILE - 1) / PDS_TILE;
    /* reach: nb h >= r, with a margin for the rounding of the darts */
    s->nb = (int)ceil(s->r * (double)s->g + 1e-9);
    if (s->nb > PDS_MAXNB)
        s->nb = PDS_MAXNB;
    s->cap = (int32_t)n;
    s->near_cell = -1;
    s->pg = periodic ? 2 * s->g : 2 * s->g + 1;
    s->rng = *r;
    pds_offsets(s);
    int64_t ncell = s->g * s->g * s->g;
    s->cell = malloc((size_t)ncell * sizeof *s->cell);
    s->xyz = malloc((size_t)s->cap * 3 * sizeof *s->xyz);
    s->near = malloc(PDS_MAXOFF * 3 * sizeof *s->near);
    s->sel = malloc(PDS_MAXOFF * 3 * sizeof *s->sel);
    s->tstart = malloc((size_t)(s->nt * s->nt * s->nt + 1)
                       * sizeof *s->tstart);
    if (s->cell == NULL || s->xyz == NULL || s->near == NULL
        || s->sel == NULL || s->tstart == NULL)
        return DL_ENOMEM;
    for (int64_t i = 0; i < ncell; i++)
        s->cell[i] = PDS_EMPTY;
    s->nact = ncell;
    return DL_OK;
}

static void pds_free(pds *s)
{
    free(s->cell);
    free(s->xyz);
    free(s->near);
    free(s->sel);
    free(s->tstart);
    free(s->act);
    free(s->probe);
}

static int gen_poisson(int64_t n, int periodic, rng *r, double **xyz,
                       int32_t *np_out)
{
    pds s;
    int rc = pds_alloc(&s, n, periodic, r);
    while (rc == DL_OK) {
        for (int rd = 0; rd < PDS_ROUNDS && s.np < s.cap; rd++)
            pds_round(&s, rd);
        if (s.lev == PDS_LEVELS || s.np >= s.cap)
            break;
        if (s.lev == 0)
            rc = pds_probes(&s);
        if (rc == DL_OK)
            rc = pds_refine(&s);
        if (s.nact == 0)
            break;
    }
    if (rc == DL_OK) {
        /* shrink to the count reached; keep the block if that fails */
        double *out = realloc(s.xyz, (size_t)s.np * 3 * sizeof *out + 1);
        *xyz = out != NULL ? out : s.xyz;
        *np_out = s.np;
        s.xyz = NULL;
    }
    pds_free(&s);
    return rc;
}

/* ---- entry point --------------------------------------------------- */

/* Grid points i / k for i = 0..k, x fastest, jittered as in gen_grid but
 * for the coordinates 0 and 1, which stay on their faces. */
static void gen_box(int64_t k, double jitter, rng *r, double *xyz)
{
    int64_t p = 0;
    double dk = (double)k;
    for (int64_t iz = 0; iz <= k; iz++)
        for (int64_t iy = 0; iy <= k; iy++)
            for (int64_t ix = 0; ix <= k; ix++, p++) {
                int64_t idx[3] = { ix, iy, iz };
                for (int j = 0; j < 3; j++) {
                    double c = (double)idx[j];
                    if (idx[j] > 0 && idx[j] < k && jitter > 0.0)
                        c += jitter * (2.0 * rng_unit(r) - 1.0);
                    xyz[3 * p + j] = idx[j] == k ? 1.0 : c / dk;
                }
            }
}

int dl_gen_points(dl_gen_kind kind, int64_t n, double jitter, int periodic,
                  uint64_t seed, double **xyz, int32_t *np_out, dl_err *err)
{
    *xyz = NULL;
    *np_out = 0;
    if (n < 1 || n > INT32_MAX)
        return dl_err_set(err, DL_EINPUT, "n = %lld: must be in [1, %d]",
                          (long long)n, INT32_MAX);
    if ((kind == DL_GEN_JITTERED || kind == DL_GEN_BOX) &&
        !(jitter >= 0.0 && jitter <= 0.5))
        return dl_err_set(err, DL_EINPUT, "jitter = %.17g: must be in "
                          "[0, 0.5]", jitter);
    rng r;
    rng_seed(&r, seed);
    if (kind == DL_GEN_POISSON) {
        if (gen_poisson(n, periodic, &r, xyz, np_out) != DL_OK)
            return dl_err_set(err, DL_ENOMEM, "poisson: out of memory for "
                              "%lld points", (long long)n);
        return DL_OK;
    }
    int64_t k = 0, np = n;
    if (kind == DL_GEN_GRID || kind == DL_GEN_JITTERED) {
        k = nearest_cube_root(n);
        np = k * k * k;
        if (np > INT32_MAX)
            return dl_err_set(err, DL_EINPUT, "n = %lld: the nearest cube "
                              "%lld^3 exceeds %d points", (long long)n,
                              (long long)k, INT32_MAX);
    } else if (kind == DL_GEN_BOX) {
        if (periodic)
            return dl_err_set(err, DL_EINPUT, "box: a bounded family (its "
                              "points lie on the faces of the cube)");
        k = nearest_cube_root(n) - 1;
        k = k < 1 ? 1 : k;
        np = (k + 1) * (k + 1) * (k + 1);
        if (np > INT32_MAX)
            return dl_err_set(err, DL_EINPUT, "n = %lld: %lld^3 points "
                              "exceed %d", (long long)n, (long long)(k + 1),
                              INT32_MAX);
    } else if (kind != DL_GEN_UNIFORM) {
        return dl_err_set(err, DL_EINPUT, "generator kind %d: unknown",
                          (int)kind);
    }
    double *p = malloc((size_t)np * 3 * sizeof *p);
    if (p == NULL)
        return dl_err_set(err, DL_ENOMEM, "%s: out of memory for %lld points",
                          k ? "grid" : "uniform", (long long)np);
    if (kind == DL_GEN_UNIFORM)
        gen_uniform(np, &r, p);
    else if (kind == DL_GEN_BOX)
        gen_box(k, jitter, &r, p);
    else
        gen_grid(k, kind == DL_GEN_JITTERED ? jitter : 0.0, periodic, &r, p);
    *xyz = p;
    *np_out = (int32_t)np;
    return DL_OK;
}
