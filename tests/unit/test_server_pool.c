/* test_server_pool.c: the worker pool and the wait registry, driven with
 * a stand-in for the desliver binary (a shell script written here) so
 * that crashes, time limits, refusals and progress happen on demand:
 * each job fails or succeeds alone, FIFO order holds with one worker,
 * cancel kills the worker, validation maps to 400/422, export produces a
 * file, and every callback runs exactly once. */
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "jobs.h"
#include "metrics.h"
#include "pool.h"
#include "problem.h"
#include "spool.h"
#include "waits.h"
#include "testhelp.h"

static const char script[] =
    "#!/bin/sh\n"
    "cmd=$1; shift\n"
    "case $cmd in\n"
    "validate)\n"
    "  case $(cat \"$1\") in\n"
    "  *BAD*) echo \"desliver: $1: malformed JSON at byte 2: expected "
    "value\" >&2; exit 1;;\n"
    "  *NAN*) echo \"desliver: $1: points[3][1] = nan: not a finite "
    "number\" >&2; exit 1;;\n"
    "  esac; echo ok; exit 0;;\n"
    "clean)\n"
    "  in=$1; out=$3\n"
    "  echo \"$in\" >> \"$(dirname \"$0\")/order.log\"\n"
    "  echo \"progress delaunay 0.5\" >&3\n"
    "  case $(cat \"$in\") in\n"
    "  *CRASH*) kill -SEGV $$;;\n"
    "  *SLEEP*) sleep 30;;\n"
    "  *REFUSE*) echo \"desliver: $in: periodic set too sparse\" >&2; "
    "exit 1;;\n"
    "  esac\n"
    "  printf '{\"points\": [[0,0,0]], \"tetrahedra\": [], \"quality\": "
    "{\"before\": {\"tets\": 0}, \"after\": {\"tets\": 0}}}\\n' > \"$out\"\n"
    "  exit 0;;\n"
    "export) printf 'exported %s\\n' \"$1\" > \"$3\"; exit 0;;\n"
    "esac\n"
    "exit 2\n";

typedef struct sync {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int finished, calls;
    dls_outcome last;
} sync_t;

static sync_t S = { PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER,
                    0, 0, { 0 } };

static void on_final(void *ctx, const char *id, int state)
{
    (void)ctx;
    (void)id;
    (void)state;
    pthread_mutex_lock(&S.mu);
    S.finished++;
    pthread_cond_broadcast(&S.cv);
    pthread_mutex_unlock(&S.mu);
}

static void on_done(void *ctx, const dls_outcome *o)
{
    (void)ctx;
    pthread_mutex_lock(&S.mu);
    S.calls++;
    S.last = *o;
    pthread_cond_broadcast(&S.cv);
    pthread_mutex_unlock(&S.mu);
}

/* Waits until *counter reaches n or 10 s pass; returns 1 on success. */
static int wait_for(int *counter, int n)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    ts.tv_sec += 10;
    pthread_mutex_lock(&S.mu);
    int rc = 0;
    while (*counter < n && rc == 0)
        rc = pthread_cond_timedwait(&S.cv, &S.mu, &ts);
    int ok = *counter >= n;
    pthread_mutex_unlock(&S.mu);
    return ok;
}

static int submit(dls_jobs *s, const char *text, char id[DLS_ID_LEN + 1])
{
    char up[256];
    snprintf(up, sizeof up, "%s/upload-XXXXXX", dls_jobs_tmpdir(s));
    int fd = mkstemp(up);
    if (fd < 0)
        return -1;
    ssize_t n = write(fd, text, strlen(text));
    close(fd);
    if (n < 0)
        return -1;
    return dls_jobs_create(s, up, id, NULL);
}

static int state_of(dls_jobs *s, const char *id, dls_job_info *j)
{
    return dls_jobs_get(s, id, j) == DL_OK ? j->state : -1;
}

static void test_jobs(dls_jobs *s, dls_pool *p, const char *dir)
{
    const char *kinds[] = { "OK1", "CRASH", "OK2", "SLEEP", "REFUSE", "OK3" };
    char ids[6][DLS_ID_LEN + 1];
    for (int i = 0; i < 6; i++)
        CHECK(submit(s, kinds[i], ids[i]) == DL_OK, "submit %s", kinds[i]);
    dls_pool_notify(p);
    CHECK(wait_for(&S.finished, 6), "all six finished (%d)", S.finished);
    dls_job_info j;
    CHECK(state_of(s, ids[0], &j) == DLS_SUCCEEDED, "OK1");
    CHECK(state_of(s, ids[1], &j) == DLS_FAILED &&
          j.error.kind == DLS_P_WORKER_CRASHED &&
          strstr(j.error.detail, "SIGSEGV") != NULL, "crash: %s",
          j.error.detail);
    CHECK(state_of(s, ids[2], &j) == DLS_SUCCEEDED, "OK2 after the crash");
    CHECK(state_of(s, ids[3], &j) == DLS_FAILED &&
          j.error.kind == DLS_P_TIME_LIMIT, "time limit: %s",
          j.error.detail);
    CHECK(state_of(s, ids[4], &j) == DLS_FAILED &&
          j.error.kind == DLS_P_INVALID_INPUT &&
          strcmp(j.error.detail, "periodic set too sparse") == 0,
          "refusal: %d '%s'", j.error.kind, j.error.detail);
    CHECK(state_of(s, ids[5], &j) == DLS_SUCCEEDED, "OK3");
    char path[512], order[4096];
    dls_jobs_file(s, ids[0], "report.json", path, sizeof path);
    CHECK(access(path, R_OK) == 0, "report cut out");
    dls_jobs_file(s, ids[0], "result.json", path, sizeof path);
    CHECK(access(path, R_OK) == 0, "result in place");
    /* One worker: jobs started in submission order. */
    snprintf(path, sizeof path, "%s/order.log", dir);
    char *log;
    size_t len;
    int pos_ok = dls_spool_read(path, sizeof order, &log, &len, NULL) ==
                 DL_OK;
    const char *last = log;
    for (int i = 0; pos_ok && i < 6; i++) {
        const char *at = strstr(log, ids[i]);
        pos_ok = at != NULL && at >= last;
        last = at;
    }
    CHECK(pos_ok, "FIFO order");
    if (log)
        free(log);
}

static void test_requests(dls_jobs *s, dls_pool *p, const char *dir)
{
    char path[512], id[DLS_ID_LEN + 1];
    snprintf(path, sizeof path, "%s/in.json", dir);
    FILE *f = fopen(path, "w");
    fputs("BAD", f);
    fclose(f);
    int calls = S.calls;
    dls_pool_validate(p, path, on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 1) && S.last.failed &&
          S.last.code == 400 && S.last.problem.offset == 2,
          "validate: 400 with offset (%d)", S.last.code);
    f = fopen(path, "w");
    fputs("NAN", f);
    fclose(f);
    dls_pool_validate(p, path, on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 2) && S.last.code == 422 &&
          strcmp(S.last.problem.path, "points[3][1]") == 0,
          "validate: 422 with path");
    f = fopen(path, "w");
    fputs("{}", f);
    fclose(f);
    dls_pool_validate(p, path, on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 3) && !S.last.failed &&
          S.last.code == 200, "validate: ok");
    /* Cancel a running job: its worker dies, the job is canceled. */
    int fin = S.finished;
    CHECK(submit(s, "SLEEP", id) == DL_OK, "submit sleeper");
    dls_pool_notify(p);
    dls_job_info j;
    for (int i = 0; i < 200 && (state_of(s, id, &j) != DLS_RUNNING ||
                                j.worker_pid == 0); i++)
        usleep(10000);
    pid_t pid = j.worker_pid;
    CHECK(j.state == DLS_RUNNING && pid > 0, "running with a pid");
    dls_pool_delete(p, id, on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 4) && S.last.code == 200, "cancel 200");
    CHECK(state_of(s, id, &j) == DLS_CANCELED, "canceled");
    CHECK(wait_for(&S.finished, fin + 1), "listener told");
    usleep(100000);
    CHECK(kill(pid, 0) != 0, "the worker is gone");
    dls_pool_delete(p, id, on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 5) && S.last.code == 204, "delete 204");
    dls_pool_delete(p, id, on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 6) && S.last.code == 404, "then 404");
    /* Export of a succeeded job. */
    dls_job_info v[16];
    int n, more;
    dls_jobs_list(s, NULL, 16, v, &n, &more);
    dls_pool_export(p, v[0].id, "vtu", on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 7) && S.last.code == 200 &&
          strstr(S.last.file, "result.vtu") && access(S.last.file, R_OK) ==
          0, "export: %s", S.last.file);
    dls_pool_export(p, v[1].id, "vtu", on_done, NULL);
    CHECK(wait_for(&S.calls, calls + 8) && S.last.code == 409,
          "export of a failed job: 409");
}

static int woke[4];
static void on_wake(void *ctx, int reason)
{
    pthread_mutex_lock(&S.mu);
    woke[(int)(intptr_t)ctx] = reason;
    S.calls++;
    pthread_cond_broadcast(&S.cv);
    pthread_mutex_unlock(&S.mu);
}

static void test_waits(void)
{
    dls_waits *w;
    CHECK(dls_waits_new(&w, NULL) == DL_OK, "waits");
    const char *a = "0123456789abcdef0123456789abcdef";
    const char *b = "fedcba9876543210fedcba9876543210";
    int calls = S.calls;
    dls_waits_add(w, a, 30, on_wake, (void *)(intptr_t)0);
    dls_waits_add(w, a, 30, on_wake, (void *)(intptr_t)1);
    dls_waits_add(w, b, 0.05, on_wake, (void *)(intptr_t)2);
    dls_waits_add(w, b, 30, on_wake, (void *)(intptr_t)3);
    CHECK(dls_waits_count(w) == 4, "four parked");
    CHECK(wait_for(&S.calls, calls + 1) && woke[2] == DLS_WAKE_TIMEOUT,
          "timeout");
    CHECK(dls_waits_fire(w, a) == 2, "fire a");
    CHECK(woke[0] == DLS_WAKE_DONE && woke[1] == DLS_WAKE_DONE, "both a");
    CHECK(dls_waits_fire(w, a) == 0, "exactly once");
    dls_waits_free(w);
    CHECK(woke[3] == DLS_WAKE_SHUTDOWN && S.calls == calls + 4,
          "shutdown wakes the rest");
}

int main(void)
{
    char dir[64] = "/tmp/test_server_pool.XXXXXX", bin[128], spool[128];
    if (mkdtemp(dir) == NULL)
        return 1;
    snprintf(bin, sizeof bin, "%s/desliver", dir);
    snprintf(spool, sizeof spool, "%s/spool", dir);
    FILE *f = fopen(bin, "w");
    fputs(script, f);
    fclose(f);
    chmod(bin, 0755);
    dls_jobs *s = NULL;
    dls_metrics *m = NULL;
    dls_pool *p = NULL;
    dl_err err = { 0 };
    const char *names[] = { "/x" };
    dls_pool_config pc = { bin, -1, 1, 1, 2, 1.0, 0, 30, 3600 };
    if (dls_jobs_open(spool, 64, &s, &err) != DL_OK ||
        dls_metrics_new(1, names, &m, &err) != DL_OK ||
        (dls_jobs_set_listener(s, on_final, NULL),
         dls_pool_new(&pc, s, m, &p, &err)) != DL_OK) {
        fprintf(stderr, "setup: %s\n", err.msg);
        return 1;
    }
    test_jobs(s, p, dir);
    test_requests(s, p, dir);
    dls_pool_stop(p);
    int calls = S.calls;
    dls_pool_validate(p, "/nonexistent", on_done, NULL);
    CHECK(S.calls == calls + 1 && S.last.code == 503, "after stop: 503 at "
          "once");
    dls_pool_free(p);
    dls_metrics_free(m);
    dls_jobs_free(s);
    test_waits();
    dls_spool_rmtree(dir, NULL);
    TEST_REPORT("test_server_pool");
}
