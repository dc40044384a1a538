/* waits.h: requests parked until a job finishes or a deadline passes (the
 * ?wait=S of the API). Each waiter's callback runs exactly once: when its
 * job is reported finished, when its deadline passes (on the registry's
 * timer thread), or at shutdown.
 * DESIGN: a waiter is removed from the registry under the lock before its
 * callback runs (outside the lock), which is what makes "exactly once"
 * hold when a finish and a timeout race. */
#ifndef DLS_WAITS_H
#define DLS_WAITS_H

#include "err.h"

enum { DLS_WAKE_DONE = 1, DLS_WAKE_TIMEOUT = 2, DLS_WAKE_SHUTDOWN = 3 };

/* reason is DLS_WAKE_*. Must not call back into the registry. */
typedef void (*dls_wake_fn)(void *ctx, int reason);

typedef struct dls_waits dls_waits;

/* Starts the registry and its timer thread. [fails: oom] */
int dls_waits_new(dls_waits **out, dl_err *err);

/* Wakes every waiter with DLS_WAKE_SHUTDOWN, stops the thread, frees;
 * accepts NULL. [fails: none] */
void dls_waits_free(dls_waits *w);

/* Parks a waiter for job id for at most seconds. After shutdown started
 * the callback runs at once with DLS_WAKE_SHUTDOWN. [fails: oom] */
int dls_waits_add(dls_waits *w, const char *id, double seconds,
                  dls_wake_fn fn, void *ctx);

/* Wakes the waiters of job id with DLS_WAKE_DONE; returns how many.
 * [fails: none] */
int dls_waits_fire(dls_waits *w, const char *id);

/* Wakes everyone with DLS_WAKE_SHUTDOWN and refuses new waiters.
 * [fails: none] */
void dls_waits_shutdown(dls_waits *w);

/* Number of parked waiters. [fails: none] */
int dls_waits_count(dls_waits *w);

#endif
