/* parallel.c: a minimal parallel-for on pthreads, and the engine's shared
 * small utilities (clock, candidate sets). Threads are created per call: the
 * engine calls it once per colour class, a few hundred times per run, which
 * costs far less than the geometry it distributes. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <time.h>

#include "engine_internal.h"
#include "order.h"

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

double dl_engine_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Shells of a spherical Fibonacci lattice at radii 1/4 .. 1, more points on
 * outer shells (roughly even density), and the origin first. */
void dl_candidates(double cand[DL_NCAND][3])
{
    static const int per_shell[4] = {5, 10, 18, 30};
    const double golden = M_PI * (3.0 - sqrt(5.0));
    int k = 0;
    cand[k][0] = cand[k][1] = cand[k][2] = 0;
    k++;
    for (int s = 0; s < 4; s++) {
        double r = (s + 1) / 4.0;
        int m = per_shell[s];
        for (int i = 0; i < m; i++) {
            double z = 1 - (2.0 * i + 1) / m;
            double rr = sqrt(1 - z * z), a = golden * i + s;
            cand[k][0] = r * rr * cos(a);
            cand[k][1] = r * rr * sin(a);
            cand[k][2] = r * z;
            k++;
        }
    }
}

void dl_candidate_rotation(uint64_t seed, int32_t i, double rot[9])
{
    uint64_t st = seed * 0x9E3779B97F4A7C15ull + (uint64_t)i;
    double q[4], nq = 0;
    for (int k = 0; k < 4; k++) {
        q[k] = (double)(dl_order_rand(&st) >> 11) * 0x1.0p-53 * 2 - 1;
        nq += q[k] * q[k];
    }
    nq = sqrt(nq);
    if (nq < 1e-3) {
        q[0] = 1; q[1] = q[2] = q[3] = 0; nq = 1;
    }
    double w = q[0] / nq, x = q[1] / nq, y = q[2] / nq, z = q[3] / nq;
    rot[0] = 1 - 2 * (y * y + z * z);
    rot[1] = 2 * (x * y - z * w);
    rot[2] = 2 * (x * z + y * w);
    rot[3] = 2 * (x * y + z * w);
    rot[4] = 1 - 2 * (x * x + z * z);
    rot[5] = 2 * (y * z - x * w);
    rot[6] = 2 * (x * z - y * w);
    rot[7] = 2 * (y * z + x * w);
    rot[8] = 1 - 2 * (x * x + y * y);
}
