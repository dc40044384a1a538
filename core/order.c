/* order.c: BRIO with Hilbert-sorted rounds; see order.h. */
#include "order.h"

#include <stdlib.h>
#include <string.h>

#include "err.h"
#include "parallel.h"

uint64_t dl_order_rand(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

enum { BITS = 16 }; /* per axis: a 48-bit key */

/* Skilling's AxesToTranspose ("Programming the Hilbert curve", 2004) as a
 * state machine. At level b his loop inverts x[0]'s lower bits or exchanges
 * them with x[i]'s, as bit b of x[i] says; so below the current level the
 * transformed axis i is always input axis pi(i), inverted when f(i): 6
 * permutations times 8 inversions, 48 states, all reachable. For the input
 * bits r of a level (axis 0 highest) the transformed bits are
 * t(i) = r(pi(i)) ^ f(i), and then, for i = 0, 1, 2 in turn, t(i) sets
 * f(0) ^= 1 and a clear t(i) swaps (pi(0), f(0)) with (pi(i), f(i)). Row s,
 * column r holds next << 6 | t; states are numbered as found breadth first
 * from the identity. test_gen checks the keys against Skilling's loops. One
 * look-up a level replaces 45 data-dependent branches. */
static const uint16_t HILBERT_STEP[48 * 8] = {
      64,  129,  194,    3,  260,  325,  390,  455,
     512,  580,  641,  709,  770,  838,   67,  903,
     388,  453,  960, 1025, 1094,  839,   66,  131,
    1153, 1221,  195, 1287,  640,  708, 1346,  454,
    1410, 1478,  259, 1543, 1600, 1668, 1729, 1797,
    1862, 1479,  258,  323,  196,    5, 1920, 1985,
    1728, 1796, 2050,    6, 2113, 2181,  387, 2247,
      68,  133,  198,    7,  256,  321,  386,  451,
       0, 2306, 1988, 1734, 2241,  515, 2373, 2119,
    2434, 2048, 1798, 2500,  579,  385, 2183,  965,
     836, 1606,  901, 1735, 1472,  514, 1537,  643,
    1670,  772, 1799,   69,  578, 1408,  707,  257,
    1345, 2240, 2565, 2372,  771, 2626, 2695,  902,
     384,  449,  964, 1029, 1090,  835,   70,  135,
     516,  576,  645,  705,  774,  834,   71,  899,
    2498, 1990, 2304, 2436,  963, 2375,  513,  581,
    1926, 1991, 1092,  837,  962, 1027, 1856, 1473,
    2753, 2821, 2112, 2180, 1091, 2631, 2690,  134,
    1285, 1607, 2881, 1155,  452, 2758, 1024,  642,
    1671,  197, 1219, 1921, 2822, 1348,  706, 2560,
    1157, 1217,  199, 1283,  644,  704, 1350,  450,
    2693,  900, 2055, 1286, 2945, 1536, 1347, 2242,
    1411, 3010, 2951, 1542, 2049, 1280, 2501, 2884,
    1858, 1475,  262,  327,  192,    1, 1924, 1989,
    1414, 1474,  263, 1539, 1604, 1664, 1733, 1793,
    1281, 1603, 2885, 1159,  448, 2754, 1028,  646,
    1667,  193, 1223, 1925, 2818, 1344,  710, 2564,
     832, 1602,  897, 1731, 1476,  518, 1541,  647,
    1666,  768, 1795,   65,  582, 1412,  711,  261,
    1859, 3015, 2946,  326, 2305, 2437, 1152, 1220,
    1923, 2887, 1601, 1669, 2562, 1030, 2752, 2820,
    1922, 1987, 1088,  833,  966, 1031, 1860, 1477,
    2689,  896, 2051, 1282, 2949, 1540, 1351, 2246,
       4, 2310, 1984, 1730, 2245,  519, 2369, 2115,
    2438, 2052, 1794, 2496,  583,  389, 2179,  961,
    1732, 1792, 2054,    2, 2117, 2177,  391, 2243,
    2625, 2307,  128, 1154, 3013, 2759,  324, 2118,
    2502, 1986, 2308, 2432,  967, 2371,  517,  577,
    2435, 1089, 1218, 2688, 2823, 1861, 2182, 2948,
    2499, 2882,  769, 2624, 2567, 2374, 1413, 3012,
    2503, 2886,  773, 2628, 2563, 2370, 1409, 3008,
    2757, 2817, 2116, 2176, 1095, 2627, 2694,  130,
    1349, 2244, 2561, 2368,  775, 2630, 2691,  898,
    2629, 2311,  132, 1158, 3009, 2755,  320, 2114,
    2439, 1093, 1222, 2692, 2819, 1857, 2178, 2944,
    1927, 2883, 1605, 1665, 2566, 1026, 2756, 2816,
    1415, 3014, 2947, 1538, 2053, 1284, 2497, 2880,
    1863, 3011, 2950,  322, 2309, 2433, 1156, 1216,
};

/* The 16 bits of v moved to every third bit (bit b to bit 3b). */
static uint64_t spread3(uint32_t v)
{
    uint64_t x = v & 0xFFFFu;
    x = (x | x << 16) & 0x0000FF0000FFull;
    x = (x | x << 8) & 0x00F00F00F00Full;
    x = (x | x << 4) & 0x0C30C30C30C3ull;
    x = (x | x << 2) & 0x249249249249ull;
    return x;
}

/* Skilling's Gray encoding on the interleaved index (axis i of level b at
 * bit 3b + 2 - i): x1 ^= x0, x2 ^= x1, then every axis of level j is
 * inverted by the parity of x2's bits above j (a suffix xor in 4 shifts). */
static uint64_t gray_encode(uint64_t k)
{
    const uint64_t AX1 = 0x492492492492ull, AX2 = 0x249249249249ull;
    k ^= (k >> 1) & AX1;
    k ^= (k >> 1) & AX2;
    uint64_t t = k & AX2;
    for (int s = 3; s < 3 * BITS; s <<= 1)
        t ^= t >> s;
    t >>= 3;
    return k ^ (t * 7);
}

uint64_t dl_order_hilbert_key(const double p[3], const double lo[3],
                              const double hi[3])
{
    uint32_t x[3];
    for (int j = 0; j < 3; j++) {
        double ext = hi[j] - lo[j];
        double u = ext > 0 ? (p[j] - lo[j]) / ext : 0.0;
        if (u < 0) u = 0;
        if (u > 1) u = 1;
        x[j] = (uint32_t)(u * ((1u << BITS) - 1));
    }
    uint64_t in = spread3(x[0]) << 2 | spread3(x[1]) << 1 | spread3(x[2]);
    uint64_t key = 0;
    unsigned s = 0; /* the state, times 8 */
    for (int b = BITS - 1; b >= 0; b--) {
        unsigned e = HILBERT_STEP[s | (unsigned)(in >> 3 * b & 7)];
        key = key << 3 | (e & 7);
        s = e >> 6 << 3;
    }
    return gray_encode(key);
}

typedef struct keyed {
    uint64_t key;
    int32_t idx;
} keyed;

static int cmp_keyed(const void *a, const void *b)
{
    const keyed *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return (x->idx > y->idx) - (x->idx < y->idx);
}

enum {
    DIGIT = 12,            /* radix bits: four passes over 48-bit keys */
    NBUCKET = 1 << DIGIT,
    PAR_KEYS = 65536       /* below this, one thread: a thread costs more */
};

/* One pass of the radix sort, cut in two halves of the input that count
 * and scatter at once: half 1's elements of a bucket go after half 0's,
 * so the pass is as stable as one scan, and the order is the same. */
typedef struct radix {
    const keyed *from;
    keyed *to;
    int32_t n;
    int shift;
    int32_t count[2][NBUCKET];
} radix;

/* Both halves work on local copies of their counts: stores into the
 * keyed array could otherwise alias them, and every element would reload
 * them. */
static void count_half(void *arg, int32_t k)
{
    radix *r = arg;
    int32_t lo, hi, c[NBUCKET] = {0};
    dl_half(r->n, k, &lo, &hi);
    const keyed *from = r->from;
    int shift = r->shift;
    for (int32_t i = lo; i < hi; i++)
        c[(from[i].key >> shift) & (NBUCKET - 1)]++;
    memcpy(r->count[k], c, sizeof c);
}

static void scatter_half(void *arg, int32_t k)
{
    radix *r = arg;
    int32_t lo, hi, at[NBUCKET]; /* where each bucket's part goes on */
    dl_half(r->n, k, &lo, &hi);
    memcpy(at, r->count[k], sizeof at);
    const keyed *from = r->from;
    keyed *to = r->to;
    int shift = r->shift;
    for (int32_t i = lo; i < hi; i++)
        to[at[(from[i].key >> shift) & (NBUCKET - 1)]++] = from[i];
}

/* LSD radix sort of a[0..n) on the 48-bit keys, stable (qsort is the
 * bottleneck otherwise), with tmp[n] as scratch; on two threads from
 * PAR_KEYS elements up, with the same result. */
static void sort_keyed(keyed *a, keyed *tmp, int32_t n, int threads, radix *r)
{
    if (n < 4096) {
        qsort(a, (size_t)n, sizeof *a, cmp_keyed);
        return;
    }
    int t = n < PAR_KEYS ? 1 : threads;
    r->n = n;
    for (r->shift = 0; r->shift < 48; r->shift += DIGIT) {
        r->from = a;
        r->to = tmp;
        dl_parallel_halves(t, count_half, r);
        for (int32_t b = 0, at = 0; b < NBUCKET; b++) {
            int32_t c0 = r->count[0][b], c1 = r->count[1][b];
            r->count[0][b] = at;
            r->count[1][b] = at + c0;
            at += c0 + c1;
        }
        dl_parallel_halves(t, scatter_half, r);
        keyed *x = a; a = tmp; tmp = x;
    }
    /* four passes: the sorted data is back in the caller's array */
}

static void bounds(const double *xyz, int32_t np, double lo[3], double hi[3])
{
    for (int j = 0; j < 3; j++)
        lo[j] = hi[j] = xyz[j];
    for (int32_t i = 0; i < np; i++)
        for (int j = 0; j < 3; j++) {
            double c = xyz[3 * (size_t)i + j];
            if (c < lo[j]) lo[j] = c;
            if (c > hi[j]) hi[j] = c;
        }
}

/* The keys of every point, in index order (the points are read in the
 * order they lie in memory, not in the shuffled one): into key[i], or
 * with NULL key into k[i] along with i. */
typedef struct keys {
    const double *xyz;
    int32_t np;
    double lo[3], hi[3];
    uint64_t *key;
    keyed *k;
} keys;

static void keys_half(void *arg, int32_t h)
{
    keys *c = arg;
    int32_t lo, hi;
    dl_half(c->np, h, &lo, &hi);
    for (int32_t i = lo; i < hi; i++) {
        uint64_t key = dl_order_hilbert_key(c->xyz + 3 * (size_t)i, c->lo,
                                            c->hi);
        if (c->key != NULL) {
            c->key[i] = key;
        } else {
            c->k[i].key = key;
            c->k[i].idx = i;
        }
    }
}

/* The scratch of an ordering: the keyed elements, the sort's second
 * buffer and counts, and for BRIO every point's key. */
typedef struct scratch {
    uint64_t *key;
    keyed *k, *tmp;
    radix *r;
} scratch;

static void scratch_free(scratch *s)
{
    free(s->key);
    free(s->k);
    free(s->tmp);
    free(s->r);
}

/* Allocates s and computes the keys: into s->key with by_point, else into
 * s->k in index order. */
static int scratch_init(scratch *s, const double *xyz, int32_t np,
                        int by_point, int threads)
{
    size_t n = (size_t)(np > 0 ? np : 1);
    s->key = by_point ? malloc(n * sizeof *s->key) : NULL;
    s->k = malloc(n * sizeof *s->k);
    s->tmp = malloc(n * sizeof *s->tmp);
    s->r = malloc(sizeof *s->r);
    if ((by_point && s->key == NULL) || s->k == NULL || s->tmp == NULL ||
        s->r == NULL) {
        scratch_free(s);
        return DL_ENOMEM;
    }
    if (np == 0)
        return DL_OK;
    keys c = {.xyz = xyz, .np = np, .key = s->key, .k = s->k};
    bounds(xyz, np, c.lo, c.hi);
    dl_parallel_halves(np < PAR_KEYS ? 1 : threads, keys_half, &c);
    return DL_OK;
}

int dl_order_hilbert(const double *xyz, int32_t np, int threads,
                     int32_t *order)
{
    scratch s;
    if (scratch_init(&s, xyz, np, 0, threads) != DL_OK)
        return DL_ENOMEM;
    sort_keyed(s.k, s.tmp, np, threads, s.r);
    for (int32_t i = 0; i < np; i++)
        order[i] = s.k[i].idx;
    scratch_free(&s);
    return DL_OK;
}

int32_t dl_order_brio_end(int32_t np, int32_t start)
{
    if (start > 0)
        return start > np / 2 ? np : 2 * start;
    int32_t end = np;
    while (end / 2 > 1000)
        end /= 2;
    return end;
}

int dl_order_brio(const double *xyz, int32_t np, uint64_t seed, int threads,
                  int32_t *order)
{
    scratch s;
    if (scratch_init(&s, xyz, np, 1, threads) != DL_OK)
        return DL_ENOMEM;
    /* shuffle, then cut into rounds of doubling size: the first round
     * holds the first np/2^r points; each round is sorted by key, stably */
    uint64_t st = seed ^ 0x5851F42D4C957F2Dull;
    for (int32_t i = 0; i < np; i++)
        order[i] = i;
    for (int32_t i = np - 1; i > 0; i--) {
        int32_t j = (int32_t)(dl_order_rand(&st) % (uint64_t)(i + 1));
        int32_t x = order[i]; order[i] = order[j]; order[j] = x;
    }
    for (int32_t start = 0, end = dl_order_brio_end(np, 0); start < np;
         start = end, end = dl_order_brio_end(np, end)) {
        int32_t n = end - start, *o = order + start;
        for (int32_t i = 0; i < n; i++) {
            s.k[i].key = s.key[o[i]];
            s.k[i].idx = o[i];
        }
        sort_keyed(s.k, s.tmp, n, threads, s.r);
        for (int32_t i = 0; i < n; i++)
            o[i] = s.k[i].idx;
    }
    scratch_free(&s);
    return DL_OK;
}
