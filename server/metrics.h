/* metrics.h: counters of the service, rendered in the Prometheus text
 * exposition format (version 0.0.4) at /metrics: jobs by state, queue
 * depth, running workers, job durations (histogram), HTTP requests by
 * route, method and status, worker restarts (workers that died of a signal
 * or were killed at a limit). Thread-safe: one mutex. */
#ifndef DLS_METRICS_H
#define DLS_METRICS_H

#include <stdint.h>

#include "buf.h"
#include "err.h"
#include "jobs.h"

typedef struct dls_metrics dls_metrics;

/* Gauges read at render time from the store and the pool. */
typedef struct dls_gauges {
    int64_t jobs[DLS_N_STATES]; /* jobs in the store per state */
    int64_t queue_capacity;     /* --queue */
    int64_t workers;            /* --workers */
    int64_t running;            /* worker processes running jobs */
    int64_t helpers;            /* validate/export children running */
    int64_t waiting;            /* requests parked by ?wait */
} dls_gauges;

/* routes[0..n_routes-1] name the route label values (path patterns); an
 * index of n_routes or more counts as "unmatched". The strings must
 * outlive the metrics. [fails: oom] */
int dls_metrics_new(int n_routes, const char *const *routes,
                    dls_metrics **out, dl_err *err);
void dls_metrics_free(dls_metrics *m);

/* One HTTP request answered. [fails: none] */
void dls_metrics_request(dls_metrics *m, int route, const char *method,
                         int status);

/* A job reached final state after seconds of running. [fails: none] */
void dls_metrics_job(dls_metrics *m, int state, double seconds);

/* A job accepted (202). [fails: none] */
void dls_metrics_submitted(dls_metrics *m);

/* A worker died abnormally (signal, time or memory limit). */
void dls_metrics_worker_restart(dls_metrics *m);

/* Appends the exposition text. [fails: oom (sticky in out)] */
void dls_metrics_render(dls_metrics *m, const dls_gauges *g, dls_buf *out);

#endif
