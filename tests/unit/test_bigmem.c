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

int main(void)
{
    test_contents();
    TEST_REPORT("test_bigmem");
}
