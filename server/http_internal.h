/* http_internal.h: what http.c (the daemon, dispatch and responses) and
 * handlers.c (the routes) share. Not for use outside server/http*.c and
 * server/handlers.c. */
#ifndef DLS_HTTP_INTERNAL_H
#define DLS_HTTP_INTERNAL_H

#include <limits.h>
#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>

#include "buf.h"
#include "http.h"
#include "jobid.h"
#include "problem.h"
#include "route.h"

struct dls_http {
    struct MHD_Daemon *d;
    const dls_config *cfg;
    dls_jobs *jobs;
    dls_pool *pool;
    dls_waits *waits;
    dls_metrics *metrics;
    char *token;             /* NULL: no authentication */
    size_t token_len;
    char *tls_cert, *tls_key;/* PEM text, NULL without TLS */
    atomic_int draining;     /* 1: new jobs get 503 */
    atomic_int parked;       /* requests suspended now */
    pthread_mutex_t mu;      /* guards the async fields of requests */
    int port;
};

/* Per-request state, from the first call of the access handler to the
 * completion callback (the only place it is freed). */
typedef struct dls_http_req {
    dls_http *srv;
    struct MHD_Connection *conn;
    int route;               /* index in the table, or -1 */
    char id[DLS_ID_LEN + 8]; /* the {id} segment, not yet validated */
    char method[12];
    char path[256];          /* for problem "instance" */
    int stage;               /* handler state machine, starts at 0 */
    int responded;           /* a response was queued */
    int status;              /* its status, for the metrics */
    int is_parked;           /* suspended, waiting for a callback */
    int fd;                  /* upload being written, -1 otherwise */
    char upload[PATH_MAX];   /* its path until the job takes it over */
    uint64_t received;       /* body bytes seen */
    int too_big, io_error;   /* body over --max-body / write failed */
    double wait_s;           /* ?wait or Prefer: wait */
    double t0;               /* monotonic start, for the log */
    /* Written by callbacks on other threads, read after the resume; both
     * under srv->mu. */
    dls_outcome outcome;
    int wake;                /* DLS_WAKE_* */
    char job_id[DLS_ID_LEN + 1]; /* job created by this request */
    char location[64];       /* sent as Location with any response */
} dls_http_req;

/* Responses: each queues one response and records its status. They
 * return an MHD_Result. The buffer's bytes are taken over. dls_http_queue
 * adds the common headers to resp, queues and destroys it. */
int dls_http_queue(dls_http_req *r, int status, struct MHD_Response *resp);
int dls_http_respond_buf(dls_http_req *r, int status, const char *ctype,
                         dls_buf *b);
int dls_http_respond_buf_hdr(dls_http_req *r, int status, const char *ctype,
                             dls_buf *b, const char *name, const char *value);
int dls_http_respond_empty(dls_http_req *r, int status);
int dls_http_respond_file(dls_http_req *r, int status, const char *ctype,
                          const char *path, const char *download_name);
int dls_http_respond_problem(dls_http_req *r, const dls_problem *p);
int dls_http_problem(dls_http_req *r, int kind, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Header and query lookups (NULL when absent). */
const char *dls_http_header(dls_http_req *r, const char *name);
const char *dls_http_arg(dls_http_req *r, const char *name);

/* ?wait=S or "Prefer: wait=S", capped at --max-wait: 0 when absent, 1
 * when parsed into *seconds, -1 when malformed. */
int dls_http_wait_param(dls_http_req *r, double *seconds);

/* Parking. dls_http_suspend must be called from the handler before the
 * request is handed to anything that may resume it; the callbacks below
 * store their result and resume. */
void dls_http_suspend(dls_http_req *r);
void dls_http_on_outcome(void *ctx, const dls_outcome *o);
void dls_http_on_wake(void *ctx, int reason);

/* Parks r until job id is final or seconds pass. Returns MHD_YES. */
int dls_http_park(dls_http_req *r, const char *id, double seconds);

/* Handlers (handlers.c). */
int dls_h_healthz(dls_http_req *r);
int dls_h_readyz(dls_http_req *r);
int dls_h_metrics(dls_http_req *r);
int dls_h_openapi(dls_http_req *r);
int dls_h_source(dls_http_req *r);
int dls_h_list(dls_http_req *r);
int dls_h_submit(dls_http_req *r);
int dls_h_status(dls_http_req *r);
int dls_h_delete(dls_http_req *r);
int dls_h_result(dls_http_req *r);
int dls_h_report(dls_http_req *r);
int dls_h_report_svg(dls_http_req *r);

#endif
