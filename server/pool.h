/* pool.h: the worker pool. Jobs never run in the daemon: a supervisor
 * thread forks + execs the desliver binary once per job
 *   desliver clean SPOOL/jobs/ID/input.json -o .../result.tmp.json
 *            --quiet --progress-fd 3 --threads T
 * under an address-space limit, kills it at the wall-clock deadline, reads
 * its "progress PHASE FRACTION" lines from fd 3, and turns its exit into
 * the job's final state (a crash fails that job alone). The same thread
 * runs the short helper children for requests: `desliver validate FILE`
 * before a job is accepted, `desliver export RESULT -o FILE` for the other
 * result formats; and carries out cancels and deletes, so that a job's
 * files have a single writer.
 * DESIGN: requests reach the supervisor through a locked list and an
 * eventfd; it sleeps in poll() on that eventfd, each child's pipe and
 * pidfd, and the nearest deadline. Completion callbacks run on the
 * supervisor thread, exactly once per request (also at shutdown). */
#ifndef DLS_POOL_H
#define DLS_POOL_H

#include <stdint.h>

#include "err.h"
#include "jobs.h"
#include "metrics.h"
#include "problem.h"

typedef struct dls_pool_config {
    const char *bin;          /* desliver executable (absolute path) */
    int bin_fd;               /* >= 0: that executable, open (so workers
                                 run the daemon's own build even if the
                                 file at bin is replaced); -1: bin */
    int workers;              /* jobs at once */
    int threads_per_job;      /* --threads of each worker */
    int helpers;              /* validate/export children at once */
    double job_time_limit;    /* seconds, 0: none */
    uint64_t job_memory_limit;/* bytes of address space, 0: none */
    double helper_time_limit; /* seconds for validate/export */
    double retention;         /* finished jobs are removed after it */
} dls_pool_config;

typedef struct dls_outcome {
    int code;            /* HTTP status to answer: 200, 204, 4xx, 5xx */
    int failed;          /* 1: problem says why */
    dls_problem problem;
    char file[4096];     /* export: the file produced */
} dls_outcome;

/* Runs on the supervisor thread; must not block. */
typedef void (*dls_done_fn)(void *ctx, const dls_outcome *o);

typedef struct dls_pool dls_pool;

/* Starts the supervisor. Borrows jobs and metrics for its lifetime.
 * [fails: oom|io] */
int dls_pool_new(const dls_pool_config *cfg, dls_jobs *jobs,
                 dls_metrics *metrics, dls_pool **out, dl_err *err);

/* Stops the supervisor: kills every child (running jobs stay "running" in
 * the spool, so they run again after a restart), answers every pending
 * request with 503 and joins. Requests made afterwards are answered at
 * once, with 503, on the caller's thread. [fails: none] */
void dls_pool_stop(dls_pool *p);

/* dls_pool_stop if needed, then frees; accepts NULL. [fails: none] */
void dls_pool_free(dls_pool *p);

/* A job was queued: start it when a worker is free. [fails: none] */
void dls_pool_notify(dls_pool *p);

/* Validates the file at path by `desliver validate`; the outcome is 200,
 * or 400 / 422 with the validator's message. [fails: oom] */
int dls_pool_validate(dls_pool *p, const char *path, dls_done_fn fn,
                      void *ctx);

/* Produces SPOOL/jobs/ID/result.FMT (fmt "vtu", "node" or "ele") unless
 * it exists; the outcome's file names it. [fails: oom] */
int dls_pool_export(dls_pool *p, const char *id, const char *fmt,
                    dls_done_fn fn, void *ctx);

/* DELETE: cancels a queued or running job (its worker is killed; outcome
 * 200) or removes a finished one (204); 404 when unknown. [fails: oom] */
int dls_pool_delete(dls_pool *p, const char *id, dls_done_fn fn, void *ctx);

/* Stops starting jobs and blocks until the running ones finish or grace
 * seconds pass; those still running then are killed (and run again after
 * a restart). [fails: none] */
void dls_pool_drain(dls_pool *p, double grace);

/* Worker and helper processes running now. [fails: none] */
int dls_pool_running(dls_pool *p);
int dls_pool_helpers(dls_pool *p);

#endif
