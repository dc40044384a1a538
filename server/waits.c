/* waits.c: see waits.h. A singly linked list: the parked requests number
 * at most the connection limit, and each fire scans it once. The timer
 * thread sleeps on a CLOCK_MONOTONIC condition variable until the earliest
 * deadline. */
#include "waits.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "jobid.h"

typedef struct waiter {
    char id[DLS_ID_LEN + 1];
    struct timespec deadline;
    dls_wake_fn fn;
    void *ctx;
    struct waiter *next;
} waiter;

struct dls_waits {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    pthread_t thread;
    waiter *head;
    int n, stopping, thread_started;
};

static int ts_before(const struct timespec *a, const struct timespec *b)
{
    return a->tv_sec < b->tv_sec ||
           (a->tv_sec == b->tv_sec && a->tv_nsec < b->tv_nsec);
}

/* Runs the callbacks of a detached list and frees it. */
static void wake_list(waiter *list, int reason)
{
    while (list != NULL) {
        waiter *next = list->next;
        list->fn(list->ctx, reason);
        free(list);
        list = next;
    }
}

/* Detaches the waiters matching id (NULL: all) or, with now non-NULL,
 * those whose deadline is not after now. Caller holds mu. */
static waiter *detach(dls_waits *w, const char *id, const struct timespec *now)
{
    waiter *out = NULL, **pp = &w->head;
    while (*pp != NULL) {
        waiter *x = *pp;
        int take = now ? !ts_before(now, &x->deadline)
                       : (id == NULL || strcmp(x->id, id) == 0);
        if (take) {
            *pp = x->next;
            x->next = out;
            out = x;
            w->n--;
        } else {
            pp = &x->next;
        }
    }
    return out;
}

static void *timer_main(void *arg)
{
    dls_waits *w = arg;
    pthread_mutex_lock(&w->mu);
    while (!w->stopping) {
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        waiter *due = detach(w, NULL, &now);
        if (due != NULL) {
            pthread_mutex_unlock(&w->mu);
            wake_list(due, DLS_WAKE_TIMEOUT);
            pthread_mutex_lock(&w->mu);
            continue;
        }
        if (w->head == NULL) {
            pthread_cond_wait(&w->cv, &w->mu);
            continue;
        }
        struct timespec first = w->head->deadline;
        for (waiter *x = w->head->next; x != NULL; x = x->next)
            if (ts_before(&x->deadline, &first))
                first = x->deadline;
        pthread_cond_timedwait(&w->cv, &w->mu, &first);
    }
    pthread_mutex_unlock(&w->mu);
    return NULL;
}

int dls_waits_new(dls_waits **out, dl_err *err)
{
    *out = NULL;
    dls_waits *w = calloc(1, sizeof *w);
    if (w == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&w->cv, &ca);
    pthread_condattr_destroy(&ca);
    pthread_mutex_init(&w->mu, NULL);
    if (pthread_create(&w->thread, NULL, timer_main, w) != 0) {
        dls_waits_free(w);
        return dl_err_set(err, DL_ENOMEM, "cannot start the timer thread");
    }
    w->thread_started = 1;
    *out = w;
    return DL_OK;
}

void dls_waits_shutdown(dls_waits *w)
{
    pthread_mutex_lock(&w->mu);
    w->stopping = 1;
    waiter *all = detach(w, NULL, NULL);
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
    wake_list(all, DLS_WAKE_SHUTDOWN);
}

void dls_waits_free(dls_waits *w)
{
    if (w == NULL)
        return;
    dls_waits_shutdown(w);
    if (w->thread_started)
        pthread_join(w->thread, NULL);
    pthread_cond_destroy(&w->cv);
    pthread_mutex_destroy(&w->mu);
    free(w);
}

int dls_waits_add(dls_waits *w, const char *id, double seconds,
                  dls_wake_fn fn, void *ctx)
{
    waiter *x = calloc(1, sizeof *x);
    if (x == NULL)
        return DL_ENOMEM;
    strncpy(x->id, id, DLS_ID_LEN);
    clock_gettime(CLOCK_MONOTONIC, &x->deadline);
    if (seconds < 0)
        seconds = 0;
    long long ns = (long long)(seconds * 1e9) + x->deadline.tv_nsec;
    x->deadline.tv_sec += (time_t)(ns / 1000000000LL);
    x->deadline.tv_nsec = (long)(ns % 1000000000LL);
    x->fn = fn;
    x->ctx = ctx;
    pthread_mutex_lock(&w->mu);
    int stopping = w->stopping;
    if (!stopping) {
        x->next = w->head;
        w->head = x;
        w->n++;
        pthread_cond_signal(&w->cv);
    }
    pthread_mutex_unlock(&w->mu);
    if (stopping) {
        free(x);
        fn(ctx, DLS_WAKE_SHUTDOWN);
    }
    return DL_OK;
}

int dls_waits_fire(dls_waits *w, const char *id)
{
    pthread_mutex_lock(&w->mu);
    waiter *list = detach(w, id, NULL);
    pthread_mutex_unlock(&w->mu);
    int n = 0;
    for (waiter *x = list; x != NULL; x = x->next)
        n++;
    wake_list(list, DLS_WAKE_DONE);
    return n;
}

int dls_waits_count(dls_waits *w)
{
    pthread_mutex_lock(&w->mu);
    int n = w->n;
    pthread_mutex_unlock(&w->mu);
    return n;
}
