/* bigmem.c: see bigmem.h. */
#include "bigmem.h"

#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

/* Below this a block cannot hold a whole 2 MiB huge page once aligned. */
#define BIG_BYTES ((size_t)4 << 20)

void *dl_big_realloc(void *p, size_t bytes)
{
    void *q = realloc(p, bytes);
#ifdef MADV_HUGEPAGE
    if (q != NULL && bytes >= BIG_BYTES) {
        long ps = sysconf(_SC_PAGESIZE);
        uintptr_t page = ps > 0 ? (uintptr_t)ps : 4096;
        uintptr_t lo = ((uintptr_t)q + page - 1) & ~(page - 1);
        uintptr_t hi = ((uintptr_t)q + bytes) & ~(page - 1);
        /* only whole pages of this block; a refusal (a kernel without
         * THP) leaves plain pages, which is all the hint can change */
        if (hi > lo)
            (void)madvise((void *)lo, hi - lo, MADV_HUGEPAGE);
    }
#endif
    return q;
}
