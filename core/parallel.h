/* parallel.h: the engine's two ways of running work on threads (threads
 * are made per call; see parallel.c). Used by the engine and by the
 * triangulated space's scans over every tet. */
#ifndef DL_PARALLEL_H
#define DL_PARALLEL_H

#include <stddef.h>
#include <stdint.h>

/* Runs fn(ctx, i) for i in [0, n) on `threads` threads; the assignment of
 * indices to threads does not affect results as long as fn(i) writes only
 * what i owns. [fails: oom] */
int dl_parallel_for(int threads, int32_t n, void (*fn)(void *, int32_t),
                    void *ctx);

/* Runs fn(ctx, k) for k in [0, n), n <= 64, each on a thread of its own
 * (the caller's for k = 0), for work that keeps per-thread state such as
 * a copy of the triangulation. A thread that cannot be started has its k
 * run by the caller afterwards, so fn must not wait for the others.
 * [fails: internal (n > 64)] */
int dl_parallel_each(int n, void (*fn)(void *, int32_t), void *ctx);

/* Runs fn(ctx, 0) and fn(ctx, 1): on two threads when threads >= 2, else
 * one after the other. For scans cut in two halves (dl_half) that keep
 * their own counts or minima and combine them in a fixed order.
 * [fails: none] */
void dl_parallel_halves(int threads, void (*fn)(void *, int32_t), void *ctx);

/* Half k (0 or 1) of the range [0, n): [*lo, *hi). */
static inline void dl_half(int32_t n, int32_t k, int32_t *lo, int32_t *hi)
{
    *lo = k ? n / 2 : 0;
    *hi = k ? n : n / 2;
}

/* The places of a stable counting sort, on two halves: on entry
 * keyplace[i] (i < n) is item i's key, in [0, nkeys), or negative for an
 * item that takes no place; on return it is the item's place in the order
 * by key, the items of one key in index order (negative keys stay).
 * start (nkeys + 1 entries, or NULL) receives where each key's run
 * begins. Returns the number of items placed, -1 when out of memory. The
 * places do not depend on threads. The tet sorts by least vertex (the
 * output's, a build's renumbering) stand on it. [fails: oom] */
int32_t dl_parallel_places(int threads, int32_t n, int32_t nkeys,
                           int32_t *keyplace, int32_t *start);

/* memcpy(dst, src, n) on `threads` threads, in fixed parts: a big copy
 * into fresh memory is bound by its page faults and by bandwidth, which
 * threads share out. [fails: none (one thread when threads cannot start)] */
void dl_parallel_copy(int threads, void *dst, const void *src, size_t n);

/* Slot ranges for a scan over s slots in parallel: chunk k of
 * dl_chunks(s) covers [k * DL_CHUNK, min(s, (k + 1) * DL_CHUNK)). Fixed
 * bounds, whatever the thread count, so per-chunk results combine in the
 * same order every time. */
#define DL_CHUNK 65536
static inline int32_t dl_chunks(int32_t s)
{
    return (s + DL_CHUNK - 1) / DL_CHUNK;
}

/* The end of chunk k of a scan over s slots (it starts at k * DL_CHUNK). */
static inline int32_t dl_chunk_end(int32_t s, int32_t k)
{
    return s - k * DL_CHUNK < DL_CHUNK ? s : (k + 1) * DL_CHUNK;
}

#endif
