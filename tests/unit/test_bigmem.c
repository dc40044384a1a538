/* test_bigmem.c: dl_big_realloc (core/bigmem.c) keeps a block's contents
 * as realloc does, and asks for huge pages on a large block only. Oracle
 * for the hint: the kernel's own record, the "hg" flag that
 * /proc/self/smaps shows on the mapping (only where the kernel has
 * transparent huge pages at all). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "parallel.h"
#include "testhelp.h"

/* Does the mapping that holds address a carry the huge-page advice?
 * 1 yes, 0 no, -1 when smaps cannot tell. */
static int advised(const void *a)
{
    FILE *f = fopen("/proc/self/smaps", "r");
    if (f == NULL)
        return -1;
    char line[512];
    int inside = 0, found = -1;
    uintptr_t x = (uintptr_t)a;
    while (fgets(line, sizeof line, f) != NULL) {
        unsigned long lo, hi;
        if (sscanf(line, "%lx-%lx ", &lo, &hi) == 2) /* a mapping's header */
            inside = x >= lo && x < hi;
        else if (inside && strncmp(line, "VmFlags:", 8) == 0) {
            found = strstr(line, " hg") != NULL;
            break;
        }
    }
    fclose(f);
    return found;
}

static int thp_kernel(void)
{
    FILE *f = fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
    if (f == NULL)
        return 0;
    fclose(f);
    return 1;
}

static void test_contents(void)
{
    size_t n0 = 1000, n1 = (size_t)16 << 20; /* 16M int32: 64 MiB */
    int32_t *a = dl_big_realloc(NULL, n0 * sizeof *a);
    CHECK(a != NULL, "small block");
    if (a == NULL)
        return;
    for (size_t i = 0; i < n0; i++)
        a[i] = (int32_t)(i * 7 + 1);
    int32_t *b = dl_big_realloc(a, n1 * sizeof *b);
    CHECK(b != NULL, "grown to 64 MiB");
    if (b == NULL) {
        free(a);
        return;
    }
    size_t bad = 0;
    for (size_t i = 0; i < n0; i++)
        bad += b[i] != (int32_t)(i * 7 + 1);
    CHECK(bad == 0, "%zu of %zu values lost on growth", bad, n0);
    for (size_t i = n0; i < n1; i++)
        b[i] = (int32_t)i;
    if (thp_kernel()) {
        int h = advised(b + n1 / 2);
        CHECK(h == 1, "the middle of a 64 MiB block is not advised "
              "for huge pages (smaps says %d)", h);
        int32_t *s = dl_big_realloc(NULL, 100 * sizeof *s);
        CHECK(s != NULL && advised(s) != 1,
              "a 400-byte block was advised (or not allocated)");
        free(s);
    }
    bad = 0;
    for (size_t i = 0; i < n1; i++)
        bad += b[i] != (i < n0 ? (int32_t)(i * 7 + 1) : (int32_t)i);
    CHECK(bad == 0, "%zu values changed by the hint", bad);
    free(b);
}

/* dl_parallel_copy: every byte, on one thread and on two, for sizes below
 * a part, across the threshold where the parts go parallel, and with a
 * tail that is no whole part. */
static void test_parallel_copy(void)
{
    const size_t sizes[] = {0, 1, 1000, (16u << 20) - 1, (40u << 20) + 12345};
    size_t big = sizes[4];
    unsigned char *src = malloc(big), *dst = malloc(big);
    CHECK(src != NULL && dst != NULL, "allocate %zu bytes", big);
    if (src == NULL || dst == NULL) {
        free(src);
        free(dst);
        return;
    }
    uint32_t x = 12345;
    for (size_t i = 0; i < big; i++) {
        x = x * 1103515245u + 12345u;
        src[i] = (unsigned char)(x >> 24);
    }
    for (int threads = 1; threads <= 2; threads++)
        for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
            memset(dst, 0xa5, big);
            dl_parallel_copy(threads, dst, src, sizes[k]);
            int same = memcmp(dst, src, sizes[k]) == 0;
            /* and nothing past the end */
            int past = sizes[k] < big && dst[sizes[k]] != 0xa5;
            CHECK(same && !past, "%d threads, %zu bytes: %s", threads,
                  sizes[k], same ? "wrote past the end" : "bytes differ");
        }
    free(src);
    free(dst);
}

/* dl_parallel_places against a plain serial oracle: the place of item i
 * is the number of placed items with a smaller key, or the same key and a
 * smaller index. Negative keys stay; start is where each key's run
 * begins. Odd and even sizes, one key or many, 1 and 2 threads. */
static void test_parallel_places(void)
{
    const int32_t sizes[] = {0, 1, 7, 100001};
    const int32_t nkeys[] = {1, 5, 1000};
    int32_t nmax = sizes[3];
    int32_t *key = malloc((size_t)nmax * sizeof *key);
    int32_t *kp = malloc((size_t)nmax * sizeof *kp);
    int32_t *want = malloc((size_t)nmax * sizeof *want);
    int32_t *start = malloc(1001 * sizeof *start);
    int32_t *count = malloc(1001 * sizeof *count);
    CHECK(key && kp && want && start && count, "allocate");
    uint32_t x = 777;
    for (size_t a = 0; a < 4 && key && kp && want && start && count; a++)
        for (size_t b = 0; b < 3; b++) {
            int32_t n = sizes[a], nk = nkeys[b];
            memset(count, 0, 1001 * sizeof *count);
            for (int32_t i = 0; i < n; i++) {
                x = x * 1103515245u + 12345u;
                key[i] = (x >> 8) % 10 == 0 ? -1 : (int32_t)((x >> 12) %
                                                       (uint32_t)nk);
                if (key[i] >= 0)
                    count[key[i]]++;
            }
            int32_t placed = 0, first[1001];
            for (int32_t k = 0; k < nk; k++) {
                first[k] = placed;
                placed += count[k];
            }
            first[nk] = placed;
            for (int32_t i = 0; i < n; i++)
                want[i] = key[i] < 0 ? key[i] : first[key[i]]++;
            for (int threads = 1; threads <= 2; threads++) {
                memcpy(kp, key, (size_t)n * sizeof *kp);
                int32_t got = dl_parallel_places(threads, n, nk, kp, start);
                int same = memcmp(kp, want, (size_t)n * sizeof *kp) == 0;
                int runs = start[nk] == placed;
                for (int32_t k = 0; k < nk && runs; k++)
                    runs = start[k] == first[k] - count[k];
                CHECK(got == placed && same && runs, "n=%d keys=%d, %d "
                      "threads: %d placed of %d, places %s, runs %s",
                      (int)n, (int)nk, threads, (int)got, (int)placed,
                      same ? "right" : "wrong", runs ? "right" : "wrong");
            }
        }
    free(key);
    free(kp);
    free(want);
    free(start);
    free(count);
}

int main(void)
{
    test_contents();
    test_parallel_copy();
    test_parallel_places();
    TEST_REPORT("test_bigmem");
}
