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

int main(void)
{
    test_contents();
    test_parallel_copy();
    TEST_REPORT("test_bigmem");
}
