/* parallel.c: a minimal parallel-for on pthreads, and the engine's clock.
 * Threads are created per call: the engine calls it once per colour class
 * and per block of quality reports, which costs far less than the geometry
 * it distributes. */
#include "parallel.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "engine_internal.h"

typedef struct job {
    void (*fn)(void *, int32_t);
    void *ctx;
    int32_t n, chunk;
    int32_t next;            /* next chunk start, under lock */
    pthread_mutex_t lock;
} job;

static void *worker(void *arg)
{
    job *j = arg;
    for (;;) {
        pthread_mutex_lock(&j->lock);
        int32_t lo = j->next;
        j->next = lo < j->n ? lo + j->chunk : lo;
        pthread_mutex_unlock(&j->lock);
        if (lo >= j->n)
            return NULL;
        int32_t hi = lo + j->chunk < j->n ? lo + j->chunk : j->n;
        for (int32_t i = lo; i < hi; i++)
            j->fn(j->ctx, i);
    }
}

int dl_parallel_for(int threads, int32_t n, void (*fn)(void *, int32_t),
                    void *ctx)
{
    if (threads <= 1 || n < 64) {
        for (int32_t i = 0; i < n; i++)
            fn(ctx, i);
        return DL_OK;
    }
    job j = {fn, ctx, n, 0, 0, PTHREAD_MUTEX_INITIALIZER};
    j.chunk = n / (threads * 8) + 1;
    pthread_t tid[64];
    int started = 0;
    if (threads > 64)
        threads = 64;
    for (int k = 1; k < threads; k++) {
        if (pthread_create(&tid[started], NULL, worker, &j) != 0)
            break; /* run with fewer threads: the results are the same */
        started++;
    }
    worker(&j);
    for (int k = 0; k < started; k++)
        pthread_join(tid[k], NULL);
    pthread_mutex_destroy(&j.lock);
    return DL_OK;
}

typedef struct each {
    void (*fn)(void *, int32_t);
    void *ctx;
    int32_t k;
} each;

static void *each_main(void *arg)
{
    each *a = arg;
    a->fn(a->ctx, a->k);
    return NULL;
}

int dl_parallel_each(int n, void (*fn)(void *, int32_t), void *ctx)
{
    enum { MAX = 64 };
    if (n > MAX)
        return DL_EINTERNAL;
    pthread_t tid[MAX];
    each arg[MAX];
    int started[MAX] = {0};
    for (int k = 1; k < n; k++) {
        arg[k] = (each){fn, ctx, k};
        started[k] = pthread_create(&tid[k], NULL, each_main, &arg[k]) == 0;
    }
    fn(ctx, 0);
    for (int k = 1; k < n; k++) {
        if (started[k])
            pthread_join(tid[k], NULL);
        else
            fn(ctx, k); /* no thread for it: the caller runs it after */
    }
    return DL_OK;
}

double dl_engine_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void dl_parallel_halves(int threads, void (*fn)(void *, int32_t), void *ctx)
{
    /* dl_parallel_each fails only past 64 threads, and runs a k whose
     * thread cannot start on the caller's */
    if (threads >= 2) {
        (void)dl_parallel_each(2, fn, ctx);
        return;
    }
    fn(ctx, 0);
    fn(ctx, 1);
}

/* dl_parallel_places on half k of the items: stage 0 counts the keys
 * into at[k], stage 1 turns each key into a place, at[k] then holding the
 * half's next place for each key. */
typedef struct places_job {
    int32_t n;
    int32_t *kp;
    int32_t *at[2];
    int stage;
} places_job;

static void places_half(void *arg, int32_t k)
{
    places_job *j = arg;
    int32_t lo, hi, *at = j->at[k];
    dl_half(j->n, k, &lo, &hi);
    for (int32_t i = lo; i < hi; i++) {
        int32_t key = j->kp[i];
        if (key < 0)
            continue;
        if (j->stage == 0)
            at[key]++;
        else
            j->kp[i] = at[key]++;
    }
}

int32_t dl_parallel_places(int threads, int32_t n, int32_t nkeys,
                           int32_t *keyplace, int32_t *start)
{
    size_t m = (size_t)(nkeys > 0 ? nkeys : 0) + 1;
    places_job j = {n, keyplace, {calloc(m, sizeof(int32_t)),
                                  calloc(m, sizeof(int32_t))}, 0};
    int32_t placed = -1;
    if (j.at[0] == NULL || j.at[1] == NULL)
        goto done;
    dl_parallel_halves(threads, places_half, &j);
    placed = 0;
    for (int32_t key = 0; key < nkeys; key++) {
        int32_t a = j.at[0][key], b = j.at[1][key];
        if (start != NULL)
            start[key] = placed;
        /* the first half's items of a key before the second's: index
         * order, as one scan would give */
        j.at[0][key] = placed;
        j.at[1][key] = placed + a;
        placed += a + b;
    }
    if (start != NULL)
        start[nkeys > 0 ? nkeys : 0] = placed;
    j.stage = 1;
    dl_parallel_halves(threads, places_half, &j);
done:
    free(j.at[0]);
    free(j.at[1]);
    return placed;
}

/* Parts of 256 KiB: dl_parallel_for splits work from 64 items on, so a
 * copy goes parallel from 16 MiB. */
enum { COPY_PART = 1 << 18 };

typedef struct copy_job {
    char *dst;
    const char *src;
    size_t n;
} copy_job;

static void copy_part(void *arg, int32_t k)
{
    copy_job *j = arg;
    size_t lo = (size_t)k * COPY_PART;
    size_t len = j->n - lo < COPY_PART ? j->n - lo : COPY_PART;
    memcpy(j->dst + lo, j->src + lo, len);
}

void dl_parallel_copy(int threads, void *dst, const void *src, size_t n)
{
    /* dl_parallel_for counts parts in int32_t: a copy of more is done in
     * runs of at most that many */
    const size_t run = (size_t)INT32_MAX * COPY_PART;
    for (size_t at = 0; at < n; at += run) {
        copy_job j = {(char *)dst + at, (const char *)src + at,
                      n - at < run ? n - at : run};
        int32_t parts = (int32_t)((j.n + COPY_PART - 1) / COPY_PART);
        /* a failed start leaves some parts undone: copying them all again
         * is harmless, the source does not change */
        if (dl_parallel_for(threads, parts, copy_part, &j) != DL_OK)
            for (int32_t k = 0; k < parts; k++)
                copy_part(&j, k);
    }
}
