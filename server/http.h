/* http.h: the HTTP front of the service, on libmicrohttpd: a thread pool
 * (epoll where available) with bounded connections and idle time. Request
 * handlers never run geometry and never block on a job: bodies are spooled
 * to a file as they arrive, validation, exports and ?wait park the request
 * (MHD_suspend_connection) until the pool or the wait registry resumes it,
 * and results are streamed from the spool (MHD_create_response_from_fd).
 * The routes and their handlers are in http.c and handlers.c. */
#ifndef DLS_HTTP_H
#define DLS_HTTP_H

#include "config.h"
#include "err.h"
#include "jobs.h"
#include "metrics.h"
#include "pool.h"
#include "waits.h"

typedef struct dls_http dls_http;

/* Names of the routes (path patterns), for the metrics labels; static.
 * [fails: none] */
const char *const *dls_http_route_names(int *n);

/* Starts listening as cfg says (reading the token and TLS files). Borrows
 * every argument for its lifetime. [fails: io|oom|input] */
int dls_http_start(const dls_config *cfg, dls_jobs *jobs, dls_pool *pool,
                   dls_waits *waits, dls_metrics *metrics, dls_http **out,
                   dl_err *err);

/* The port listened on (the one picked when cfg asked for 0). */
int dls_http_port(const dls_http *h);

/* Stops accepting connections and refuses new jobs (503); requests in
 * progress go on. [fails: none] */
void dls_http_drain(dls_http *h);

/* Waits up to seconds until no request is parked. [fails: none] */
void dls_http_wait_idle(dls_http *h, double seconds);

/* Stops the daemon and frees; every parked request must have been woken
 * (by dls_waits_shutdown and dls_pool_stop). Accepts NULL. */
void dls_http_free(dls_http *h);

#endif
