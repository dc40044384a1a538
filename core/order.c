/* order.c: BRIO with Hilbert-sorted rounds; see order.h. */
#include "order.h"

#include <stdlib.h>

#include "err.h"

uint64_t dl_order_rand(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Skilling's transform ("Programming the Hilbert curve", 2004): turns axis
 * coordinates into the transposed Hilbert index, then interleaves. */
uint64_t dl_order_hilbert_key(const double p[3], const double lo[3],
                              const double hi[3])
{
    enum { BITS = 16 };
    uint32_t x[3];
    for (int j = 0; j < 3; j++) {
        double ext = hi[j] - lo[j];
        double u = ext > 0 ? (p[j] - lo[j]) / ext : 0.0;
        if (u < 0) u = 0;
        if (u > 1) u = 1;
        x[j] = (uint32_t)(u * ((1u << BITS) - 1));
    }
    for (uint32_t q = 1u << (BITS - 1); q > 1; q >>= 1) {
        uint32_t pm = q - 1;
        for (int i = 0; i < 3; i++) {
            if (x[i] & q) {
                x[0] ^= pm;
            } else {
                uint32_t t = (x[0] ^ x[i]) & pm;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
    }
    x[1] ^= x[0];
    x[2] ^= x[1];
    uint32_t t = 0;
    for (uint32_t q = 1u << (BITS - 1); q > 1; q >>= 1)
        if (x[2] & q)
            t ^= q - 1;
    for (int i = 0; i < 3; i++)
        x[i] ^= t;
    uint64_t key = 0;
    for (int b = BITS - 1; b >= 0; b--)
        for (int i = 0; i < 3; i++)
            key = (key << 1) | ((x[i] >> b) & 1u);
    return key;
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

/* LSD radix sort on the 48-bit keys: qsort is the bottleneck otherwise. */
static int sort_keyed(keyed *a, int32_t n)
{
    if (n < 4096) {
        qsort(a, (size_t)n, sizeof *a, cmp_keyed);
        return DL_OK;
    }
    keyed *tmp = malloc((size_t)n * sizeof *tmp);
    if (tmp == NULL)
        return DL_ENOMEM;
    for (int shift = 0; shift < 48; shift += 12) {
        int32_t count[4097] = {0};
        for (int32_t i = 0; i < n; i++)
            count[((a[i].key >> shift) & 4095) + 1]++;
        for (int b = 0; b < 4096; b++)
            count[b + 1] += count[b];
        for (int32_t i = 0; i < n; i++)
            tmp[count[(a[i].key >> shift) & 4095]++] = a[i];
        keyed *x = a; a = tmp; tmp = x;
    }
    /* four passes: the sorted data is back in the caller's array */
    free(tmp);
    return DL_OK;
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

int dl_order_hilbert(const double *xyz, int32_t np, int32_t *order)
{
    double lo[3], hi[3];
    bounds(xyz, np, lo, hi);
    keyed *k = malloc((size_t)(np > 0 ? np : 1) * sizeof *k);
    if (k == NULL)
        return DL_ENOMEM;
    for (int32_t i = 0; i < np; i++) {
        k[i].key = dl_order_hilbert_key(xyz + 3 * (size_t)i, lo, hi);
        k[i].idx = i;
    }
    int rc = sort_keyed(k, np);
    for (int32_t i = 0; rc == DL_OK && i < np; i++)
        order[i] = k[i].idx;
    free(k);
    return rc;
}

int dl_order_brio(const double *xyz, int32_t np, uint64_t seed,
                  int32_t *order)
{
    double lo[3], hi[3];
    bounds(xyz, np, lo, hi);
    keyed *k = malloc((size_t)(np > 0 ? np : 1) * sizeof *k);
    if (k == NULL)
        return DL_ENOMEM;
    /* shuffle, then cut into rounds of doubling size: the first round
     * holds the first np/2^r points */
    uint64_t st = seed ^ 0x5851F42D4C957F2Dull;
    for (int32_t i = 0; i < np; i++)
        order[i] = i;
    for (int32_t i = np - 1; i > 0; i--) {
        int32_t j = (int32_t)(dl_order_rand(&st) % (uint64_t)(i + 1));
        int32_t x = order[i]; order[i] = order[j]; order[j] = x;
    }
    int32_t start = 0;
    int32_t end = np;
    while (end / 2 > 1000)
        end /= 2;
    int rc = DL_OK;
    while (start < np && rc == DL_OK) {
        int32_t n = end - start;
        for (int32_t i = 0; i < n; i++) {
            int32_t v = order[start + i];
            k[i].key = dl_order_hilbert_key(xyz + 3 * (size_t)v, lo, hi);
            k[i].idx = v;
        }
        rc = sort_keyed(k, n);
        for (int32_t i = 0; rc == DL_OK && i < n; i++)
            order[start + i] = k[i].idx;
        start = end;
        end = (end > np / 2) ? np : 2 * end;
    }
    free(k);
    return rc;
}
