/* pool.c: see pool.h. All children are tracked in one array of slots
 * owned by the supervisor thread; only the request list, the stop/drain
 * flags and two atomic counters are shared with other threads. */
#include "pool.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "proc.h"
#include "report.h"
#include "spool.h"

enum { R_VALIDATE, R_EXPORT, R_DELETE };

typedef struct request {
    int kind;
    char path[PATH_MAX];          /* validate: the upload */
    char id[DLS_ID_LEN + 1];      /* export, delete */
    char fmt[8];                  /* export */
    dls_done_fn fn;
    void *ctx;
    struct request *next;
} request;

typedef struct child {
    int used, is_job;
    pid_t pid;
    int pidfd, rfd;               /* rfd: progress (job) or stderr pipe */
    char buf[4096];               /* partial line, or captured stderr */
    size_t blen;
    double deadline, t_start;     /* monotonic seconds; deadline 0: none */
    int killed_for_time, canceled, shutdown_kill;
    char id[DLS_ID_LEN + 1];
    request *req;                 /* helpers */
    char tmpdir[PATH_MAX], outfile[PATH_MAX];
} child;

struct dls_pool {
    dls_pool_config cfg;
    dls_jobs *jobs;
    dls_metrics *metrics;
    pthread_t thread;
    int thread_started;
    pthread_mutex_t mu;           /* guards the fields up to wake_fd */
    request *in_head, *in_tail;
    int stopping, stopped, draining;
    double drain_deadline;
    int wake_fd;
    request *wait_head, *wait_tail; /* helpers waiting for a slot */
    child *kids;
    int nkids;
    double next_sweep;
    atomic_int running, helpers_running;
    char threads_arg[16];
};

static double mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void outcome_problem(dls_outcome *o, int kind, int status,
                            const char *detail)
{
    memset(o, 0, sizeof *o);
    o->failed = 1;
    dls_problem_set(&o->problem, kind, "%s", detail);
    o->problem.status = status;
    o->code = status ? status : dls_problem_status(kind);
}

static void answer(request *r, const dls_outcome *o)
{
    r->fn(r->ctx, o);
    free(r);
}

static void answer_shutdown(request *r)
{
    dls_outcome o;
    outcome_problem(&o, DLS_P_SHUTTING_DOWN, 0,
                    "the service is shutting down; retry later");
    answer(r, &o);
}

/* ---- requests from other threads ---- */

static int submit(dls_pool *p, request *r)
{
    pthread_mutex_lock(&p->mu);
    int stopped = p->stopping || p->stopped;
    if (!stopped) {
        if (p->in_tail)
            p->in_tail->next = r;
        else
            p->in_head = r;
        p->in_tail = r;
    }
    pthread_mutex_unlock(&p->mu);
    if (stopped)
        answer_shutdown(r);
    else
        dls_pool_notify(p);
    return DL_OK;
}

static request *new_request(int kind, dls_done_fn fn, void *ctx)
{
    request *r = calloc(1, sizeof *r);
    if (r != NULL) {
        r->kind = kind;
        r->fn = fn;
        r->ctx = ctx;
    }
    return r;
}

void dls_pool_notify(dls_pool *p)
{
    uint64_t one = 1;
    ssize_t n = write(p->wake_fd, &one, sizeof one);
    (void)n;   /* EAGAIN: the counter is already non-zero, so it wakes */
}

int dls_pool_validate(dls_pool *p, const char *path, dls_done_fn fn,
                      void *ctx)
{
    request *r = new_request(R_VALIDATE, fn, ctx);
    if (r == NULL)
        return DL_ENOMEM;
    if (dls_path(r->path, sizeof r->path, NULL, "%s", path) != DL_OK) {
        free(r);
        return DL_ERANGE;
    }
    return submit(p, r);
}

int dls_pool_export(dls_pool *p, const char *id, const char *fmt,
                    dls_done_fn fn, void *ctx)
{
    request *r = new_request(R_EXPORT, fn, ctx);
    if (r == NULL)
        return DL_ENOMEM;
    snprintf(r->id, sizeof r->id, "%s", id);
    snprintf(r->fmt, sizeof r->fmt, "%s", fmt);
    return submit(p, r);
}

int dls_pool_delete(dls_pool *p, const char *id, dls_done_fn fn, void *ctx)
{
    request *r = new_request(R_DELETE, fn, ctx);
    if (r == NULL)
        return DL_ENOMEM;
    snprintf(r->id, sizeof r->id, "%s", id);
    return submit(p, r);
}

int dls_pool_running(dls_pool *p)
{
    return atomic_load(&p->running);
}

int dls_pool_helpers(dls_pool *p)
{
    return atomic_load(&p->helpers_running);
}

/* ---- starting children ---- */

static child *free_slot(dls_pool *p)
{
    for (int i = 0; i < p->nkids; i++)
        if (!p->kids[i].used)
            return &p->kids[i];
    return NULL;
}

/* Spawns argv with stdout to /dev/null, stderr to err_fd, a pipe on
 * child_fd (3 for workers, 2 for helpers: then err_fd is ignored) whose
 * read end goes to c->rfd. */
static int spawn(dls_pool *p, child *c, const char *const *argv, int err_fd,
                 int child_fd, uint64_t mem, dl_err *err)
{
    int pfd[2];
    if (pipe2(pfd, O_CLOEXEC) != 0)
        return dl_err_set(err, DL_EIO, "pipe: %s", strerror(errno));
    fcntl(pfd[0], F_SETFL, O_NONBLOCK);
    dls_spawn s = { argv, -1, child_fd == 2 ? pfd[1] : err_fd,
                    child_fd == 3 ? pfd[1] : -1, mem, p->cfg.bin_fd };
    int rc = dls_proc_spawn(&s, &c->pid, &c->pidfd, err);
    close(pfd[1]);
    if (rc != DL_OK) {
        close(pfd[0]);
        return rc;
    }
    c->used = 1;
    c->rfd = pfd[0];
    c->blen = 0;
    c->t_start = mono();
    c->killed_for_time = c->canceled = c->shutdown_kill = 0;
    return DL_OK;
}

static void fail_job(dls_pool *p, const char *id, int kind,
                     const char *detail)
{
    dls_job_error e = { kind, 0, "" };
    snprintf(e.detail, sizeof e.detail, "%s", detail);
    dl_err err = { 0 };
    if (dls_jobs_finish(p->jobs, id, DLS_FAILED, &e, &err) != DL_OK &&
        err.code != DL_EINPUT)
        fprintf(stderr, "desliver serve: job %s: %s\n", id, err.msg);
}

static int start_job(dls_pool *p, child *c, const dls_job_info *job,
                     dl_err *err)
{
    char input[PATH_MAX], out[PATH_MAX], log[PATH_MAX];
    if (dls_jobs_file(p->jobs, job->id, "input.json", input, sizeof input) ||
        dls_jobs_file(p->jobs, job->id, "result.tmp.json", out, sizeof out) ||
        dls_jobs_file(p->jobs, job->id, "worker.log", log, sizeof log))
        return dl_err_set(err, DL_ERANGE, "spool path too long");
    int logfd = open(log, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (logfd < 0)
        return dl_err_set(err, DL_EIO, "%s: %s", log, strerror(errno));
    const char *argv[] = { p->cfg.bin, "clean", input, "-o", out,
                     "--quiet", "--progress-fd", "3", "--threads",
                     p->threads_arg, NULL };
    int rc = spawn(p, c, argv, logfd, 3, p->cfg.job_memory_limit, err);
    close(logfd);
    if (rc != DL_OK)
        return rc;
    c->is_job = 1;
    c->req = NULL;
    snprintf(c->id, sizeof c->id, "%s", job->id);
    c->deadline = p->cfg.job_time_limit > 0
                      ? c->t_start + p->cfg.job_time_limit : 0;
    dls_jobs_set_worker(p->jobs, job->id, (int)c->pid);
    atomic_fetch_add(&p->running, 1);
    return DL_OK;
}

static void start_jobs(dls_pool *p)
{
    while (atomic_load(&p->running) < p->cfg.workers) {
        child *c = free_slot(p);
        dls_job_info job;
        dl_err err = { 0 };
        if (c == NULL)
            return;
        int taken = dls_jobs_take_next(p->jobs, &job, &err);
        if (taken == 0)
            return;
        if (taken == 1 && start_job(p, c, &job, &err) == DL_OK)
            continue;
        char detail[400];
        snprintf(detail, sizeof detail, "cannot start a worker: %s",
                 err.msg);
        fail_job(p, job.id, DLS_P_INTERNAL, detail);
        dls_metrics_job(p->metrics, DLS_FAILED, 0);
    }
}

/* A helper request that needs no child is answered here (1 returned). */
static int export_prepare(dls_pool *p, child *c, request *r, char *result,
                          dls_outcome *o)
{
    dls_job_info job;
    char final[PATH_MAX], name[32];
    snprintf(name, sizeof name, "result.%s", r->fmt);
    if (dls_jobs_get(p->jobs, r->id, &job) != DL_OK) {
        outcome_problem(o, DLS_P_NOT_FOUND, 0, "no such job");
        return 1;
    }
    if (job.state != DLS_SUCCEEDED) {
        outcome_problem(o, DLS_P_NOT_READY, 0, "the job has not succeeded");
        return 1;
    }
    if (dls_jobs_file(p->jobs, r->id, name, final, sizeof final) ||
        dls_jobs_file(p->jobs, r->id, "result.json", result, PATH_MAX) ||
        dls_path(c->tmpdir, sizeof c->tmpdir, NULL, "%s/export-XXXXXX",
                 dls_jobs_tmpdir(p->jobs))) {
        outcome_problem(o, DLS_P_INTERNAL, 0, "spool path too long");
        return 1;
    }
    if (access(final, R_OK) == 0) {
        memset(o, 0, sizeof *o);
        o->code = 200;
        snprintf(o->file, sizeof o->file, "%s", final);
        return 1;
    }
    if (mkdtemp(c->tmpdir) == NULL ||
        dls_path(c->outfile, sizeof c->outfile, NULL, "%s/%s", c->tmpdir,
                 name) != DL_OK) {
        outcome_problem(o, DLS_P_INTERNAL, 0, "cannot create a temporary "
                        "directory for the export");
        return 1;
    }
    return 0;
}

static void start_helper(dls_pool *p, child *c, request *r)
{
    char result[PATH_MAX], input[PATH_MAX];
    dls_outcome o;
    dl_err err = { 0 };
    c->tmpdir[0] = c->outfile[0] = '\0';
    if (r->kind == R_EXPORT && export_prepare(p, c, r, result, &o)) {
        answer(r, &o);
        return;
    }
    const char *vargv[] = { p->cfg.bin, "validate", r->path, NULL };
    if (r->kind == R_EXPORT &&
        dls_jobs_file(p->jobs, r->id, "input.json", input, sizeof input))
        input[0] = '\0';
    const char *eargv[] = { p->cfg.bin, "export", result, "-o", c->outfile,
                            "--original", input, NULL };
    int rc = spawn(p, c, r->kind == R_VALIDATE ? vargv : eargv, -1, 2, 0,
                   &err);
    if (rc != DL_OK) {
        if (c->tmpdir[0])
            dls_spool_rmtree(c->tmpdir, NULL);
        outcome_problem(&o, DLS_P_INTERNAL, 0, err.msg);
        answer(r, &o);
        return;
    }
    c->is_job = 0;
    c->req = r;
    c->id[0] = '\0';
    c->deadline = p->cfg.helper_time_limit > 0
                      ? c->t_start + p->cfg.helper_time_limit : 0;
    atomic_fetch_add(&p->helpers_running, 1);
}

static void start_helpers(dls_pool *p)
{
    while (p->wait_head != NULL &&
           atomic_load(&p->helpers_running) < p->cfg.helpers) {
        child *c = free_slot(p);
        if (c == NULL)
            return;
        request *r = p->wait_head;
        p->wait_head = r->next;
        if (p->wait_head == NULL)
            p->wait_tail = NULL;
        r->next = NULL;
        start_helper(p, c, r);
    }
}

/* ---- children ending ---- */

/* Reads what the pipe holds now; returns 0 at end of file. */
static int pump(dls_pool *p, child *c)
{
    char tmp[4096];
    for (;;) {
        ssize_t n = read(c->rfd, tmp, sizeof tmp);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            return 1;   /* EAGAIN: nothing more now */
        if (n == 0)
            return 0;
        for (ssize_t i = 0; i < n; i++) {
            if (!c->is_job) {   /* stderr of a helper: keep the start */
                if (c->blen < sizeof c->buf - 1)
                    c->buf[c->blen++] = tmp[i];
                continue;
            }
            if (tmp[i] != '\n') {
                if (c->blen < sizeof c->buf - 1)
                    c->buf[c->blen++] = tmp[i];
                continue;
            }
            c->buf[c->blen] = '\0';
            char phase[24];
            double f;
            if (dls_parse_progress(c->buf, phase, sizeof phase, &f))
                dls_jobs_progress(p->jobs, c->id, phase, f);
            c->blen = 0;
        }
    }
}

static void release(child *c)
{
    if (c->rfd >= 0)
        close(c->rfd);
    if (c->pidfd >= 0)
        close(c->pidfd);
    c->rfd = c->pidfd = -1;
    c->used = 0;
    c->pid = -1;
}

/* The last error line of a worker's log (its last 4 KiB). */
static void log_tail(dls_pool *p, const char *id, char *line, size_t size)
{
    char path[PATH_MAX], buf[4097];
    line[0] = '\0';
    if (dls_jobs_file(p->jobs, id, "worker.log", path, sizeof path))
        return;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return;
    off_t end = lseek(fd, 0, SEEK_END);
    off_t from = end > 4096 ? end - 4096 : 0;
    ssize_t n = pread(fd, buf, 4096, from);
    close(fd);
    if (n <= 0)
        return;
    buf[n] = '\0';
    dls_cli_last_error(buf, line, size);
}

/* A worker exited 0: move the result into place and cut the report. */
static void job_succeeded(dls_pool *p, const char *id)
{
    char tmp[PATH_MAX], final[PATH_MAX], dir[PATH_MAX];
    dl_err err = { 0 };
    if (dls_jobs_file(p->jobs, id, "result.tmp.json", tmp, sizeof tmp) ||
        dls_jobs_file(p->jobs, id, "result.json", final, sizeof final) ||
        dls_jobs_file(p->jobs, id, "", dir, sizeof dir)) {
        fail_job(p, id, DLS_P_INTERNAL, "spool path too long");
        return;
    }
    int rc = dls_spool_fsync(tmp, &err);
    if (rc == DL_OK)
        rc = dls_report_extract(tmp, dir, &err);
    if (rc == DL_OK)
        rc = dls_spool_rename(tmp, final, 0, &err);   /* see finish */
    if (rc != DL_OK) {
        char detail[400];
        snprintf(detail, sizeof detail, "the worker's result is unusable: "
                 "%s", err.msg);
        fail_job(p, id, DLS_P_INTERNAL, detail);
        return;
    }
    if (dls_jobs_finish(p->jobs, id, DLS_SUCCEEDED, NULL, &err) != DL_OK &&
        err.code != DL_EINPUT)
        fprintf(stderr, "desliver serve: job %s: %s\n", id, err.msg);
}

static void job_failed(dls_pool *p, child *c, int wstatus, long maxrss_kb)
{
    char line[512], input[PATH_MAX];
    dls_problem pr;
    int status;
    /* The worker's last words, without "desliver: " and the spool path. */
    log_tail(p, c->id, line, sizeof line);
    dls_jobs_file(p->jobs, c->id, "input.json", input, sizeof input);
    dls_problem_from_cli(line, input, &status, &pr);
    dls_exit e = { wstatus, c->killed_for_time, p->cfg.job_time_limit,
                   p->cfg.job_memory_limit, maxrss_kb, pr.detail };
    dls_job_error je = { DLS_P_JOB_FAILED, 0, "" };
    int end = dls_describe_exit(&e, je.detail, sizeof je.detail);
    if (end == DLS_END_EXIT) {
        /* The worker refused the job with a message: keep its place and,
         * for input errors found only by the engine, its 4xx status. */
        if (status == 0 && WEXITSTATUS(wstatus) == 1)
            status = dls_cli_status_guess(pr.detail);
        if (status >= 400 && status < 500) {
            je.kind = DLS_P_INVALID_INPUT;
            je.status = status;
        }
        if (pr.detail[0])
            snprintf(je.detail, sizeof je.detail, "%s", pr.detail);
    } else {
        je.kind = end == DLS_END_TIME ? DLS_P_TIME_LIMIT
                : end == DLS_END_MEMORY ? DLS_P_MEMORY_LIMIT
                : DLS_P_WORKER_CRASHED;
        dls_metrics_worker_restart(p->metrics);
    }
    dl_err err = { 0 };
    if (dls_jobs_finish(p->jobs, c->id, DLS_FAILED, &je, &err) != DL_OK &&
        err.code != DL_EINPUT)
        fprintf(stderr, "desliver serve: job %s: %s\n", c->id, err.msg);
}

static void job_ended(dls_pool *p, child *c, int wstatus, long maxrss_kb)
{
    double secs = mono() - c->t_start;
    atomic_fetch_sub(&p->running, 1);
    if (c->shutdown_kill)
        return;   /* stays "running" in the spool: it runs again */
    if (c->canceled) {
        char tmp[PATH_MAX];
        if (dls_jobs_file(p->jobs, c->id, "result.tmp.json", tmp,
                          sizeof tmp) == DL_OK)
            unlink(tmp);
        dls_metrics_job(p->metrics, DLS_CANCELED, secs);
        return;
    }
    if (!c->killed_for_time && WIFEXITED(wstatus) &&
        WEXITSTATUS(wstatus) == 0)
        job_succeeded(p, c->id);
    else
        job_failed(p, c, wstatus, maxrss_kb);
    dls_job_info info;
    int state = dls_jobs_get(p->jobs, c->id, &info) == DL_OK ? info.state
                                                            : DLS_FAILED;
    dls_metrics_job(p->metrics, state, secs);
}

/* The validator's verdict. Its contract: exit 0 when the file would be
 * accepted; otherwise exit 1 and a first line "desliver: FILE: DETAIL" on
 * stderr, optionally "desliver: FILE: STATUS: DETAIL" (STATUS 400 for
 * malformed JSON, 422 for the rest); without STATUS the detail decides
 * (dls_cli_status_guess). Any other exit is the validator's failure. */
static void validate_ended(child *c, int wstatus, dls_outcome *o)
{
    char line[512];
    c->buf[c->blen] = '\0';
    dls_cli_first_error(c->buf, line, sizeof line);
    if (!c->killed_for_time && WIFEXITED(wstatus) &&
        WEXITSTATUS(wstatus) == 0) {
        memset(o, 0, sizeof *o);
        o->code = 200;
        return;
    }
    int status = 0, code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
    dls_problem pr;
    dls_problem_from_cli(line, c->req->path, &status, &pr);
    if (status == 0 && code == 1 && line[0])
        status = dls_cli_status_guess(pr.detail);
    if (c->killed_for_time || status == 0 || status >= 500) {
        char detail[600];
        char sb[32];
        if (c->killed_for_time)
            snprintf(detail, sizeof detail, "validation took longer than "
                     "%g s", 0.0 + (c->deadline - c->t_start));
        else if (WIFSIGNALED(wstatus))
            snprintf(detail, sizeof detail, "the validator was killed by "
                     "signal %d (%s)", WTERMSIG(wstatus),
                     dls_signal_name(WTERMSIG(wstatus), sb, sizeof sb));
        else
            snprintf(detail, sizeof detail, "the validator failed (exit "
                     "status %d)%s%s", code, line[0] ? ": " : "", line);
        outcome_problem(o, DLS_P_INTERNAL, 0, detail);
        return;
    }
    int kind = status == 400 ? DLS_P_MALFORMED_JSON : DLS_P_INVALID_INPUT;
    outcome_problem(o, kind, status, pr.detail[0] ? pr.detail
                                                  : "the input was refused");
    o->problem.offset = pr.offset;
    memcpy(o->problem.path, pr.path, sizeof pr.path);
}

static void export_ended(dls_pool *p, child *c, int wstatus, dls_outcome *o)
{
    char final[PATH_MAX], name[32], line[512];
    c->buf[c->blen] = '\0';
    dls_cli_first_error(c->buf, line, sizeof line);
    snprintf(name, sizeof name, "result.%s", c->req->fmt);
    int ok = !c->killed_for_time && WIFEXITED(wstatus) &&
             WEXITSTATUS(wstatus) == 0 && access(c->outfile, R_OK) == 0;
    /* .node and .ele come as a pair: keep both for the next request. */
    const char *pair = strcmp(c->req->fmt, "node") == 0 ? "ele"
                     : strcmp(c->req->fmt, "ele") == 0 ? "node" : NULL;
    char sib[PATH_MAX], sib_final[PATH_MAX], sib_name[32];
    if (ok && pair != NULL) {
        snprintf(sib_name, sizeof sib_name, "result.%s", pair);
        if (dls_path(sib, sizeof sib, NULL, "%s/%s", c->tmpdir, sib_name)
                == DL_OK &&
            dls_jobs_file(p->jobs, c->req->id, sib_name, sib_final,
                          sizeof sib_final) == DL_OK &&
            access(sib, R_OK) == 0)
            rename(sib, sib_final);
    }
    if (ok && dls_jobs_file(p->jobs, c->req->id, name, final,
                            sizeof final) == DL_OK &&
        rename(c->outfile, final) == 0) {
        memset(o, 0, sizeof *o);
        o->code = 200;
        snprintf(o->file, sizeof o->file, "%s", final);
    } else {
        char detail[600];
        snprintf(detail, sizeof detail, "the export to %s failed%s%s",
                 c->req->fmt, line[0] ? ": " : "", line);
        outcome_problem(o, DLS_P_INTERNAL, 0, detail);
    }
    dls_spool_rmtree(c->tmpdir, NULL);
}

static void helper_ended(dls_pool *p, child *c, int wstatus)
{
    dls_outcome o;
    atomic_fetch_sub(&p->helpers_running, 1);
    pump(p, c);   /* the child is gone: this reads to end of file */
    if (c->shutdown_kill) {
        if (c->tmpdir[0])
            dls_spool_rmtree(c->tmpdir, NULL);
        answer_shutdown(c->req);
    } else {
        if (c->req->kind == R_VALIDATE)
            validate_ended(c, wstatus, &o);
        else
            export_ended(p, c, wstatus, &o);
        answer(c->req, &o);
    }
    c->req = NULL;
}

/* Reaps c if it has exited; 1 when it did. */
static int reap(dls_pool *p, child *c)
{
    int wstatus;
    struct rusage ru;
    memset(&ru, 0, sizeof ru);
    pid_t r = wait4(c->pid, &wstatus, WNOHANG, &ru);
    if (r == 0 || (r < 0 && errno == EINTR))
        return 0;
    if (r < 0) {
        /* ECHILD: someone else reaped it; nothing to learn from it. */
        fprintf(stderr, "desliver serve: lost child %d: %s\n", (int)c->pid,
                strerror(errno));
        wstatus = 0x7f00;   /* exit status 127 */
    }
    if (c->is_job)
        job_ended(p, c, wstatus, ru.ru_maxrss);
    else
        helper_ended(p, c, wstatus);
    release(c);
    return 1;
}

/* ---- requests on the supervisor ---- */

static child *job_child(dls_pool *p, const char *id)
{
    for (int i = 0; i < p->nkids; i++)
        if (p->kids[i].used && p->kids[i].is_job &&
            strcmp(p->kids[i].id, id) == 0)
            return &p->kids[i];
    return NULL;
}

static void do_delete(dls_pool *p, request *r)
{
    dls_outcome o;
    dls_job_info job;
    dl_err err = { 0 };
    memset(&o, 0, sizeof o);
    if (dls_jobs_get(p->jobs, r->id, &job) != DL_OK) {
        outcome_problem(&o, DLS_P_NOT_FOUND, 0, "no such job");
    } else if (dls_state_final(job.state)) {
        if (dls_jobs_remove(p->jobs, r->id, &err) == DL_OK ||
            err.code == DL_EIO)
            o.code = 204;
        else
            outcome_problem(&o, DLS_P_NOT_FOUND, 0, "no such job");
    } else {
        child *c = job.state == DLS_RUNNING ? job_child(p, r->id) : NULL;
        if (c != NULL) {
            c->canceled = 1;
            kill(c->pid, SIGKILL);
        }
        if (dls_jobs_finish(p->jobs, r->id, DLS_CANCELED, NULL, &err) !=
            DL_OK && err.code != DL_EINPUT)
            fprintf(stderr, "desliver serve: job %s: %s\n", r->id, err.msg);
        if (c == NULL)
            dls_metrics_job(p->metrics, DLS_CANCELED, 0);
        o.code = 200;
    }
    answer(r, &o);
}

static void handle_requests(dls_pool *p, request *list)
{
    while (list != NULL) {
        request *r = list;
        list = r->next;
        r->next = NULL;
        if (r->kind == R_DELETE) {
            do_delete(p, r);
            continue;
        }
        if (p->wait_tail)
            p->wait_tail->next = r;
        else
            p->wait_head = r;
        p->wait_tail = r;
    }
}

/* ---- the loop ---- */

static int any_child(const dls_pool *p, int jobs_only)
{
    for (int i = 0; i < p->nkids; i++)
        if (p->kids[i].used && (!jobs_only || p->kids[i].is_job))
            return 1;
    return 0;
}

static void kill_children(dls_pool *p, int jobs_only)
{
    for (int i = 0; i < p->nkids; i++) {
        child *c = &p->kids[i];
        if (!c->used || (jobs_only && !c->is_job) || c->shutdown_kill)
            continue;
        c->shutdown_kill = 1;
        kill(c->pid, SIGKILL);
    }
}

static void check_deadlines(dls_pool *p, double now)
{
    for (int i = 0; i < p->nkids; i++) {
        child *c = &p->kids[i];
        if (c->used && c->deadline > 0 && now >= c->deadline &&
            !c->killed_for_time && !c->canceled && !c->shutdown_kill) {
            c->killed_for_time = 1;
            kill(c->pid, SIGKILL);
        }
    }
}

/* Waits for the next event (a request, pipe data, an exit, a deadline)
 * and handles what is ready; limit is a monotonic time to wake by. */
static void wait_events(dls_pool *p, double limit)
{
    struct pollfd fds[1 + 2 * 512];
    child *owner[1 + 2 * 512];
    int n = 0, no_pidfd = 0;
    fds[n++] = (struct pollfd){ p->wake_fd, POLLIN, 0 };
    for (int i = 0; i < p->nkids && n < 1 + 2 * 512 - 1; i++) {
        child *c = &p->kids[i];
        if (!c->used)
            continue;
        if (c->deadline > 0 && !c->killed_for_time && c->deadline < limit)
            limit = c->deadline;
        if (c->rfd >= 0) {
            owner[n] = c;
            fds[n++] = (struct pollfd){ c->rfd, POLLIN, 0 };
        }
        if (c->pidfd >= 0) {
            owner[n] = c;
            fds[n++] = (struct pollfd){ c->pidfd, POLLIN, 0 };
        } else {
            no_pidfd = 1;
        }
    }
    double now = mono();
    int ms = limit <= now ? 0 : (int)((limit - now) * 1000) + 1;
    if (no_pidfd && ms > 20)
        ms = 20;   /* no pidfd: poll for exits */
    int r = poll(fds, (nfds_t)n, ms);
    if (r > 0 && (fds[0].revents & POLLIN)) {
        uint64_t v;
        ssize_t got = read(p->wake_fd, &v, sizeof v);
        (void)got;
    }
    for (int i = 1; r > 0 && i < n; i++) {
        child *c = owner[i];
        if (!c->used || fds[i].revents == 0)
            continue;
        if (fds[i].fd == c->rfd && pump(p, c) == 0) {
            close(c->rfd);
            c->rfd = -1;
        }
    }
    for (int i = 0; i < p->nkids; i++)
        if (p->kids[i].used)
            reap(p, &p->kids[i]);
}

static void sweep(dls_pool *p, double now)
{
    if (now < p->next_sweep)
        return;
    double every = p->cfg.retention / 4;
    p->next_sweep = now + (every < 1 ? 1 : (every > 60 ? 60 : every));
    dls_jobs_sweep(p->jobs, dls_now(), p->cfg.retention);
}

static void *supervisor(void *arg)
{
    dls_pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->mu);
        request *in = p->in_head;
        p->in_head = p->in_tail = NULL;
        int stopping = p->stopping, draining = p->draining;
        double drain_deadline = p->drain_deadline;
        pthread_mutex_unlock(&p->mu);
        handle_requests(p, in);
        double now = mono();
        if (stopping) {
            kill_children(p, 0);
            if (!any_child(p, 0))
                break;
        } else {
            start_helpers(p);
            if (!draining)
                start_jobs(p);
            if (draining && now >= drain_deadline)
                kill_children(p, 1);
            sweep(p, now);
        }
        check_deadlines(p, now);
        double limit = now + 1;
        if (draining && drain_deadline < limit)
            limit = drain_deadline;
        if (!stopping && p->next_sweep < limit)
            limit = p->next_sweep;
        wait_events(p, limit);
    }
    while (p->wait_head != NULL) {
        request *r = p->wait_head;
        p->wait_head = r->next;
        answer_shutdown(r);
    }
    return NULL;
}

/* ---- lifetime ---- */

int dls_pool_new(const dls_pool_config *cfg, dls_jobs *jobs,
                 dls_metrics *metrics, dls_pool **out, dl_err *err)
{
    *out = NULL;
    dls_pool *p = calloc(1, sizeof *p);
    if (p == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    p->cfg = *cfg;
    if (p->cfg.workers < 1)
        p->cfg.workers = 1;
    if (p->cfg.helpers < 1)
        p->cfg.helpers = 1;
    p->jobs = jobs;
    p->metrics = metrics;
    p->nkids = p->cfg.workers + p->cfg.helpers;
    if (p->nkids > 512)
        return free(p), dl_err_set(err, DL_ERANGE, "too many workers");
    snprintf(p->threads_arg, sizeof p->threads_arg, "%d",
             cfg->threads_per_job < 1 ? 1 : cfg->threads_per_job);
    pthread_mutex_init(&p->mu, NULL);
    atomic_init(&p->running, 0);
    atomic_init(&p->helpers_running, 0);
    p->kids = calloc((size_t)p->nkids, sizeof *p->kids);
    p->wake_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (p->kids == NULL || p->wake_fd < 0) {
        dl_err_set(err, DL_ENOMEM, "cannot set up the worker pool");
        dls_pool_free(p);
        return DL_ENOMEM;
    }
    for (int i = 0; i < p->nkids; i++)
        p->kids[i].rfd = p->kids[i].pidfd = -1;
    if (pthread_create(&p->thread, NULL, supervisor, p) != 0) {
        dl_err_set(err, DL_ENOMEM, "cannot start the supervisor thread");
        dls_pool_free(p);
        return DL_ENOMEM;
    }
    p->thread_started = 1;
    *out = p;
    return DL_OK;
}

void dls_pool_drain(dls_pool *p, double grace)
{
    pthread_mutex_lock(&p->mu);
    p->draining = 1;
    p->drain_deadline = mono() + grace;
    pthread_mutex_unlock(&p->mu);
    dls_pool_notify(p);
    while (atomic_load(&p->running) > 0) {
        struct timespec ts = { 0, 20 * 1000 * 1000 };
        nanosleep(&ts, NULL);
    }
}

void dls_pool_stop(dls_pool *p)
{
    pthread_mutex_lock(&p->mu);
    int was = p->stopping;
    p->stopping = 1;
    pthread_mutex_unlock(&p->mu);
    if (was || !p->thread_started)
        return;
    dls_pool_notify(p);
    pthread_join(p->thread, NULL);
    pthread_mutex_lock(&p->mu);
    p->stopped = 1;
    pthread_mutex_unlock(&p->mu);
}

void dls_pool_free(dls_pool *p)
{
    if (p == NULL)
        return;
    dls_pool_stop(p);
    if (p->wake_fd >= 0)
        close(p->wake_fd);
    free(p->kids);
    pthread_mutex_destroy(&p->mu);
    free(p);
}
