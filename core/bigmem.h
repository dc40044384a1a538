/* bigmem.h: realloc for the arrays that grow with the mesh (tets, their
 * neighbours, points, per-tet caches). At a million points these are
 * hundreds of megabytes walked in no cache-friendly order, so each 4 KiB
 * page costs a fault when first touched and a TLB miss on every visit; the
 * kernel is asked to back them with huge pages, where it allows that
 * (Linux with transparent huge pages in "madvise" mode, Debian's default).
 * The hint changes speed only, never contents. */
#ifndef DL_BIGMEM_H
#define DL_BIGMEM_H

#include <stddef.h>

/* realloc(p, bytes), then the hint when the block is large. NULL when the
 * allocation fails (p is then untouched, as with realloc). [fails: oom] */
void *dl_big_realloc(void *p, size_t bytes);

#endif
