/* jobs.h: the job store: every accepted job, in memory and in the spool.
 * Spool layout: SPOOL/jobs/ID/{input.json, status.json, result.json,
 * report.json, error.json, worker.log}; SPOOL/tmp/ holds uploads not yet
 * accepted. status.json carries the state and a sequence number that fixes
 * the FIFO order across restarts.
 * DESIGN: one mutex guards the in-memory table; readers get copies
 * (dls_job_info), never pointers. After creation, a job's files are written
 * by one thread only, the pool's supervisor, so status writes never race.
 * Creation (an HTTP thread) writes the files first and makes the job
 * visible only once they are durable, so a 202 is only sent for a job that
 * survives kill -9. */
#ifndef DLS_JOBS_H
#define DLS_JOBS_H

#include <stddef.h>
#include <stdint.h>

#include "err.h"
#include "jobid.h"

enum { DLS_QUEUED, DLS_RUNNING, DLS_SUCCEEDED, DLS_FAILED, DLS_CANCELED,
       DLS_N_STATES };

/* "queued", ... / the state of a name, or -1. [fails: none] */
const char *dls_state_name(int state);
int dls_state_parse(const char *name);

/* 1 for succeeded, failed and canceled. [fails: none] */
int dls_state_final(int state);

typedef struct dls_job_error {
    int kind;            /* DLS_P_* of problem.h */
    int status;          /* HTTP status to report, 0: the kind's */
    char detail[512];    /* what went wrong */
} dls_job_error;

typedef struct dls_job_info {  /* a snapshot of one job */
    char id[DLS_ID_LEN + 1];
    uint64_t seq;        /* acceptance order */
    int state;           /* DLS_QUEUED... */
    char phase[24];      /* engine phase while running, else "" */
    double progress;     /* 0..1 within the phase */
    double created, started, finished; /* Unix seconds, 0: not yet */
    int worker_pid;      /* while running, else 0 */
    int attempts;        /* times a worker was started for it */
    int queue_pos;       /* 1-based position while queued, else 0 */
    dls_job_error error; /* when state is DLS_FAILED */
} dls_job_info;

typedef struct dls_jobs dls_jobs;

/* Called (outside the lock) each time a job reaches a final state. */
typedef void (*dls_jobs_listener)(void *ctx, const char *id, int state);

/* Opens (creating if needed) the spool at dir, reloads every job in it:
 * finished ones as they were, queued and running ones queued again in
 * their original order; removes leftovers of interrupted creations and
 * uploads. queue_cap bounds the queued jobs. [fails: oom|io] */
int dls_jobs_open(const char *dir, int queue_cap, dls_jobs **out,
                  dl_err *err);

/* Frees the store (not the spool); accepts NULL. [fails: none] */
void dls_jobs_free(dls_jobs *s);

/* Sets the listener; call before other threads use the store. */
void dls_jobs_set_listener(dls_jobs *s, dls_jobs_listener fn, void *ctx);

/* SPOOL/tmp, for uploads (same file system as the jobs). */
const char *dls_jobs_tmpdir(const dls_jobs *s);

/* SPOOL/jobs/ID/name (name "" gives the directory). [fails: range] */
int dls_jobs_file(const dls_jobs *s, const char *id, const char *name,
                  char *buf, size_t size);

/* Accepts the upload at path (moved into the job): a new queued job whose
 * id goes to id. DL_ERANGE when the queue is full. [fails: range|io|oom] */
int dls_jobs_create(dls_jobs *s, const char *upload, char id[DLS_ID_LEN + 1],
                    dl_err *err);

/* Copies the job's state to out; DL_EINPUT when there is no such job.
 * [fails: input] */
int dls_jobs_get(dls_jobs *s, const char *id, dls_job_info *out);

/* Up to limit jobs in acceptance order, starting after job `after` (NULL:
 * from the first); *more is 1 when others follow. DL_EINPUT when after is
 * unknown. [fails: input] */
int dls_jobs_list(dls_jobs *s, const char *after, int limit,
                  dls_job_info *out, int *n, int *more);

/* Jobs per state and whether a new job would be refused. [fails: none] */
void dls_jobs_counts(dls_jobs *s, int64_t counts[DLS_N_STATES]);
int dls_jobs_queue_full(dls_jobs *s);

/* --- Supervisor only --- */

/* The oldest queued job becomes running (status written); 1 when one was
 * taken (copied to out), 0 when none is queued. [fails: io] */
int dls_jobs_take_next(dls_jobs *s, dls_job_info *out, dl_err *err);

/* Volatile progress of a running job (not written to the spool). */
void dls_jobs_progress(dls_jobs *s, const char *id, const char *phase,
                       double fraction);
void dls_jobs_set_worker(dls_jobs *s, const char *id, int pid);

/* Moves a queued or running job to a final state (e for DLS_FAILED, else
 * NULL), writing error.json and status.json, then tells the listener.
 * DL_EINPUT when the job is unknown or already final. [fails: io|input] */
int dls_jobs_finish(dls_jobs *s, const char *id, int state,
                    const dls_job_error *e, dl_err *err);

/* Forgets a finished job and removes its directory. [fails: input|io] */
int dls_jobs_remove(dls_jobs *s, const char *id, dl_err *err);

/* Removes finished jobs whose finish time is older than now - retention;
 * returns how many. [fails: none] */
int dls_jobs_sweep(dls_jobs *s, double now, double retention);

/* Wall-clock Unix time in seconds. [fails: none] */
double dls_now(void);

#endif
