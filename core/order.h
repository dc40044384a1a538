/* order.h: spatially coherent insertion orders for Delaunay construction.
 * BRIO (Amenta, Choi, Rote): points are split into rounds of doubling size
 * at random, each round sorted along a Hilbert curve, so that a walk from the
 * last inserted tet is short and insertion stays O(n log n) in practice. */
#ifndef DL_ORDER_H
#define DL_ORDER_H

#include <stdint.h>

/* Writes a permutation of 0..np-1 into order. Deterministic in seed; the
 * same whatever the thread count. [fails: oom] */
int dl_order_brio(const double *xyz, int32_t np, uint64_t seed, int threads,
                  int32_t *order);

/* Where the BRIO round of np points that starts at `start` ends: rounds
 * are [0, f), [f, 2f), [2f, 4f), ..., the last one ending at np. The
 * builder uses them to insert a round's points in parallel.
 * [fails: none] */
int32_t dl_order_brio_end(int32_t np, int32_t start);

/* Writes the permutation of 0..np-1 that sorts the points along a Hilbert
 * curve (ties by index). The engine numbers points this way internally so
 * that neighbours in space are neighbours in memory. [fails: oom] */
int dl_order_hilbert(const double *xyz, int32_t np, int threads,
                     int32_t *order);

/* Hilbert index (16 bits per axis) of p within the box lo..hi.
 * [fails: none] */
uint64_t dl_order_hilbert_key(const double p[3], const double lo[3],
                              const double hi[3]);

/* splitmix64: the project's one PRNG step (state advanced in place). */
uint64_t dl_order_rand(uint64_t *state);

#endif
