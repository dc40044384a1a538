/* jobs.c: see jobs.h. Two index arrays over the same job records: by_seq
 * (acceptance order, for listing) and by_id (sorted by id, for lookup by
 * binary search); the queue is a doubly linked list in seq order. Inserts
 * and removals memmove pointers: O(n) with a tiny constant, plenty for the
 * thousands of jobs a spool holds. */
#include "jobs.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "buf.h"
#include "problem.h"
#include "spool.h"

typedef struct job {
    dls_job_info info;
    struct job *qprev, *qnext;   /* queue links while queued */
} job;

struct dls_jobs {
    pthread_mutex_t mu;
    char dir[PATH_MAX - 64];     /* the spool */
    char jobs_dir[PATH_MAX - 32];/* SPOOL/jobs */
    char tmp_dir[PATH_MAX - 32]; /* SPOOL/tmp */
    job **by_seq, **by_id;
    size_t n, cap;
    job *qhead, *qtail;
    int queue_cap, queued, reserved;
    uint64_t next_seq;
    dls_jobs_listener listener;
    void *listener_ctx;
};

static const char *const state_names[DLS_N_STATES] = {
    "queued", "running", "succeeded", "failed", "canceled"
};

const char *dls_state_name(int state)
{
    return state >= 0 && state < DLS_N_STATES ? state_names[state] : "?";
}

int dls_state_parse(const char *name)
{
    for (int i = 0; i < DLS_N_STATES; i++)
        if (name != NULL && strcmp(name, state_names[i]) == 0)
            return i;
    return -1;
}

int dls_state_final(int state)
{
    return state == DLS_SUCCEEDED || state == DLS_FAILED ||
           state == DLS_CANCELED;
}

double dls_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ---- index maintenance (caller holds mu) ---- */

static size_t id_lower_bound(const dls_jobs *s, const char *id)
{
    size_t lo = 0, hi = s->n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (strcmp(s->by_id[mid]->info.id, id) < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

static job *find(const dls_jobs *s, const char *id)
{
    size_t i = id_lower_bound(s, id);
    if (i < s->n && strcmp(s->by_id[i]->info.id, id) == 0)
        return s->by_id[i];
    return NULL;
}

static size_t seq_lower_bound(const dls_jobs *s, uint64_t seq)
{
    size_t lo = 0, hi = s->n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (s->by_seq[mid]->info.seq < seq)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

static int insert(dls_jobs *s, job *j)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 64;
        job **a = realloc(s->by_seq, cap * sizeof *a);
        if (a == NULL)
            return DL_ENOMEM;
        s->by_seq = a;
        job **b = realloc(s->by_id, cap * sizeof *b);
        if (b == NULL)
            return DL_ENOMEM;
        s->by_id = b;
        s->cap = cap;
    }
    size_t i = seq_lower_bound(s, j->info.seq);
    memmove(s->by_seq + i + 1, s->by_seq + i, (s->n - i) * sizeof(job *));
    s->by_seq[i] = j;
    i = id_lower_bound(s, j->info.id);
    memmove(s->by_id + i + 1, s->by_id + i, (s->n - i) * sizeof(job *));
    s->by_id[i] = j;
    s->n++;
    return DL_OK;
}

static void unindex(dls_jobs *s, job *j)
{
    size_t i = seq_lower_bound(s, j->info.seq);
    memmove(s->by_seq + i, s->by_seq + i + 1, (s->n - i - 1) * sizeof(job *));
    i = id_lower_bound(s, j->info.id);
    memmove(s->by_id + i, s->by_id + i + 1, (s->n - i - 1) * sizeof(job *));
    s->n--;
}

/* Queue insertion in seq order, searching from the tail (new jobs almost
 * always go last). */
static void enqueue(dls_jobs *s, job *j)
{
    job *after = s->qtail;
    while (after != NULL && after->info.seq > j->info.seq)
        after = after->qprev;
    j->qprev = after;
    j->qnext = after ? after->qnext : s->qhead;
    if (j->qnext)
        j->qnext->qprev = j;
    else
        s->qtail = j;
    if (after)
        after->qnext = j;
    else
        s->qhead = j;
    s->queued++;
}

static void dequeue(dls_jobs *s, job *j)
{
    if (j->qprev)
        j->qprev->qnext = j->qnext;
    else
        s->qhead = j->qnext;
    if (j->qnext)
        j->qnext->qprev = j->qprev;
    else
        s->qtail = j->qprev;
    j->qprev = j->qnext = NULL;
    s->queued--;
}

/* ---- spool records ---- */

int dls_jobs_file(const dls_jobs *s, const char *id, const char *name,
                  char *buf, size_t size)
{
    if (!dls_id_valid(id))
        return DL_EINPUT;
    return dls_path(buf, size, NULL, "%s/%s%s%s", s->jobs_dir, id,
                    name[0] ? "/" : "", name);
}

/* status.json; sync DLS_SYNC_ALL also makes the earlier renames in the
 * job's directory (input, result, report, error) durable. */
static int write_status(const dls_jobs *s, const dls_job_info *i, int sync,
                        dl_err *err)
{
    char dir[PATH_MAX];
    int rc = dls_jobs_file(s, i->id, "", dir, sizeof dir);
    if (rc != DL_OK)
        return dl_err_set(err, rc, "job %s: bad path", i->id);
    dls_buf b;
    dls_buf_init(&b);
    dls_buf_printf(&b, "{\"id\": \"%s\", \"seq\": %llu, \"state\": \"%s\", "
                   "\"created\": %.6f, \"started\": %.6f, "
                   "\"finished\": %.6f, \"attempts\": %d}\n", i->id,
                   (unsigned long long)i->seq, dls_state_name(i->state),
                   i->created, i->started, i->finished, i->attempts);
    rc = dls_buf_ok(&b);
    if (rc == DL_OK)
        rc = dls_spool_write(dir, "status.json", b.data, b.len, sync, err);
    else
        dl_err_set(err, rc, "out of memory");
    dls_buf_free(&b);
    return rc;
}

static int write_error(const dls_jobs *s, const char *id,
                       const dls_job_error *e, dl_err *err)
{
    char dir[PATH_MAX];
    if (dls_jobs_file(s, id, "", dir, sizeof dir) != DL_OK)
        return dl_err_set(err, DL_ERANGE, "job %s: bad path", id);
    dls_buf b;
    dls_buf_init(&b);
    dls_buf_printf(&b, "{\"kind\": \"%s\", \"status\": %d, \"detail\": ",
                   dls_problem_slug(e->kind), e->status);
    dls_buf_json_str(&b, e->detail);
    dls_buf_puts(&b, "}\n");
    int rc = dls_buf_ok(&b);
    if (rc == DL_OK)
        rc = dls_spool_write(dir, "error.json", b.data, b.len,
                             DLS_SYNC_FILE, err);
    dls_buf_free(&b);
    return rc;
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : 0;
}

static void read_error(const dls_jobs *s, job *j)
{
    char path[PATH_MAX], *text;
    size_t len;
    dls_job_error *e = &j->info.error;
    e->kind = DLS_P_INTERNAL;
    e->status = 0;
    snprintf(e->detail, sizeof e->detail, "the job failed (no error "
             "record)");
    if (dls_jobs_file(s, j->info.id, "error.json", path, sizeof path) ||
        dls_spool_read(path, 1 << 16, &text, &len, NULL) != DL_OK)
        return;
    cJSON *o = cJSON_ParseWithLength(text, len);
    free(text);
    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(o, "kind");
    const cJSON *detail = cJSON_GetObjectItemCaseSensitive(o, "detail");
    if (cJSON_IsString(kind) && dls_problem_kind(kind->valuestring) >= 0)
        e->kind = dls_problem_kind(kind->valuestring);
    e->status = (int)num(o, "status");
    if (cJSON_IsString(detail))
        snprintf(e->detail, sizeof e->detail, "%s", detail->valuestring);
    cJSON_Delete(o);
}

/* ---- recovery ---- */

/* Parses status.json of job id into a new record; NULL when the job must
 * be dropped (*drop = 1: never completed its creation) or skipped. */
static job *load_one(dls_jobs *s, const char *id, int *drop)
{
    char path[PATH_MAX], *text;
    size_t len;
    dl_err err = { 0 };
    *drop = 0;
    if (dls_jobs_file(s, id, "status.json", path, sizeof path) != DL_OK)
        return NULL;
    if (access(path, F_OK) != 0 && errno == ENOENT) {
        *drop = 1;
        return NULL;
    }
    if (dls_spool_read(path, 1 << 16, &text, &len, &err) != DL_OK) {
        fprintf(stderr, "desliver serve: spool: skipping %s\n", err.msg);
        return NULL;
    }
    cJSON *o = cJSON_ParseWithLength(text, len);
    free(text);
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(o, "state");
    int state = cJSON_IsString(st) ? dls_state_parse(st->valuestring) : -1;
    job *j = state >= 0 ? calloc(1, sizeof *j) : NULL;
    if (j == NULL) {
        fprintf(stderr, "desliver serve: spool: skipping %s: %s\n", path,
                state < 0 ? "no valid state" : "out of memory");
        cJSON_Delete(o);
        return NULL;
    }
    memcpy(j->info.id, id, DLS_ID_LEN);   /* validated: 32 hex digits */
    j->info.id[DLS_ID_LEN] = '\0';
    j->info.seq = (uint64_t)num(o, "seq");
    j->info.state = state;
    j->info.created = num(o, "created");
    j->info.started = num(o, "started");
    j->info.finished = num(o, "finished");
    j->info.attempts = (int)num(o, "attempts");
    cJSON_Delete(o);
    return j;
}

/* A job that was queued or running when the daemon stopped runs again;
 * a succeeded job whose result is missing too (cannot happen with the
 * write order of the pool, but the spool may have been tampered with). */
static void revive(dls_jobs *s, job *j)
{
    char path[PATH_MAX];
    if (j->info.state == DLS_SUCCEEDED &&
        dls_jobs_file(s, j->info.id, "result.json", path, sizeof path) ==
            DL_OK && access(path, R_OK) == 0)
        return;
    if (j->info.state == DLS_FAILED) {
        read_error(s, j);
        return;
    }
    if (j->info.state == DLS_CANCELED)
        return;
    if (dls_jobs_file(s, j->info.id, "result.tmp.json", path,
                      sizeof path) == DL_OK)
        unlink(path);
    j->info.state = DLS_QUEUED;
    j->info.started = 0;
    j->info.finished = 0;
    enqueue(s, j);
}

static int load_all(dls_jobs *s, dl_err *err)
{
    DIR *d = opendir(s->jobs_dir);
    if (d == NULL)
        return dl_err_set(err, DL_EIO, "%s: %s", s->jobs_dir,
                          strerror(errno));
    struct dirent *e;
    int rc = DL_OK;
    while (rc == DL_OK && (e = readdir(d)) != NULL) {
        if (!dls_id_valid(e->d_name))
            continue;
        int drop;
        job *j = load_one(s, e->d_name, &drop);
        if (j == NULL) {
            char path[PATH_MAX];
            if (drop && dls_jobs_file(s, e->d_name, "", path,
                                      sizeof path) == DL_OK)
                dls_spool_rmtree(path, NULL);
            continue;
        }
        if (j->info.seq >= s->next_seq)
            s->next_seq = j->info.seq + 1;
        rc = insert(s, j);
        if (rc != DL_OK) {
            free(j);
            dl_err_set(err, rc, "out of memory loading the spool");
        }
    }
    closedir(d);
    /* Queue in seq order: revive walks by_seq, enqueue appends. */
    for (size_t i = 0; rc == DL_OK && i < s->n; i++)
        revive(s, s->by_seq[i]);
    return rc;
}

int dls_jobs_open(const char *dir, int queue_cap, dls_jobs **out,
                  dl_err *err)
{
    *out = NULL;
    dls_jobs *s = calloc(1, sizeof *s);
    if (s == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    pthread_mutex_init(&s->mu, NULL);
    s->queue_cap = queue_cap;
    s->next_seq = 1;
    int rc = dls_path(s->dir, sizeof s->dir, err, "%s", dir);
    if (rc == DL_OK)
        rc = dls_path(s->jobs_dir, sizeof s->jobs_dir, err, "%s/jobs", dir);
    if (rc == DL_OK)
        rc = dls_path(s->tmp_dir, sizeof s->tmp_dir, err, "%s/tmp", dir);
    if (rc == DL_OK)
        rc = dls_spool_mkdir(s->dir, err);
    if (rc == DL_OK)
        rc = dls_spool_mkdir(s->jobs_dir, err);
    if (rc == DL_OK) {
        /* Uploads that were never accepted: nobody got a 202 for them. */
        dls_spool_rmtree(s->tmp_dir, NULL);
        rc = dls_spool_mkdir(s->tmp_dir, err);
    }
    if (rc == DL_OK)
        rc = load_all(s, err);
    if (rc != DL_OK) {
        dls_jobs_free(s);
        return rc;
    }
    *out = s;
    return DL_OK;
}

void dls_jobs_free(dls_jobs *s)
{
    if (s == NULL)
        return;
    for (size_t i = 0; i < s->n; i++)
        free(s->by_seq[i]);
    free(s->by_seq);
    free(s->by_id);
    pthread_mutex_destroy(&s->mu);
    free(s);
}

void dls_jobs_set_listener(dls_jobs *s, dls_jobs_listener fn, void *ctx)
{
    s->listener = fn;
    s->listener_ctx = ctx;
}

const char *dls_jobs_tmpdir(const dls_jobs *s)
{
    return s->tmp_dir;
}

/* ---- creation and queries ---- */

static int reserve_slot(dls_jobs *s, uint64_t *seq)
{
    pthread_mutex_lock(&s->mu);
    int full = s->queued + s->reserved >= s->queue_cap;
    if (!full) {
        s->reserved++;
        *seq = s->next_seq++;
    }
    pthread_mutex_unlock(&s->mu);
    return full ? DL_ERANGE : DL_OK;
}

/* The files of a new job, durable before the job becomes visible. */
static int create_files(dls_jobs *s, const char *upload, dls_job_info *i,
                        dl_err *err)
{
    char dir[PATH_MAX], input[PATH_MAX];
    int rc = dls_jobs_file(s, i->id, "", dir, sizeof dir);
    if (rc == DL_OK)
        rc = dls_jobs_file(s, i->id, "input.json", input, sizeof input);
    if (rc != DL_OK)
        return dl_err_set(err, DL_ERANGE, "spool path too long");
    if (mkdir(dir, 0700) != 0)
        return dl_err_set(err, DL_EIO, "mkdir %s: %s", dir, strerror(errno));
    rc = dls_spool_fsync(upload, err);
    if (rc == DL_OK)
        rc = dls_spool_rename(upload, input, 0, err);
    if (rc == DL_OK)
        rc = write_status(s, i, DLS_SYNC_ALL, err);
    if (rc == DL_OK)
        rc = dls_spool_fsync(s->jobs_dir, err);
    if (rc != DL_OK)
        dls_spool_rmtree(dir, NULL);
    return rc;
}

int dls_jobs_create(dls_jobs *s, const char *upload, char id[DLS_ID_LEN + 1],
                    dl_err *err)
{
    uint64_t seq;
    if (reserve_slot(s, &seq) != DL_OK)
        return dl_err_set(err, DL_ERANGE, "the queue holds %d jobs",
                          s->queue_cap);
    job *j = calloc(1, sizeof *j);
    int rc = j ? dls_id_new(j->info.id, err)
               : dl_err_set(err, DL_ENOMEM, "out of memory");
    if (rc == DL_OK) {
        j->info.seq = seq;
        j->info.state = DLS_QUEUED;
        j->info.created = dls_now();
        rc = create_files(s, upload, &j->info, err);
    }
    pthread_mutex_lock(&s->mu);
    s->reserved--;
    if (rc == DL_OK && (rc = insert(s, j)) != DL_OK)
        dl_err_set(err, rc, "out of memory");
    if (rc == DL_OK) {
        enqueue(s, j);
        memcpy(id, j->info.id, DLS_ID_LEN + 1);
    }
    pthread_mutex_unlock(&s->mu);
    if (rc != DL_OK)
        free(j);
    return rc;
}

static void snapshot(const dls_jobs *s, const job *j, dls_job_info *out)
{
    *out = j->info;
    out->queue_pos = 0;
    if (j->info.state != DLS_QUEUED)
        return;
    int pos = 1;
    for (const job *q = s->qhead; q != NULL && q != j; q = q->qnext)
        pos++;
    out->queue_pos = pos;
}

int dls_jobs_get(dls_jobs *s, const char *id, dls_job_info *out)
{
    if (!dls_id_valid(id))
        return DL_EINPUT;
    pthread_mutex_lock(&s->mu);
    job *j = find(s, id);
    if (j != NULL)
        snapshot(s, j, out);
    pthread_mutex_unlock(&s->mu);
    return j ? DL_OK : DL_EINPUT;
}

int dls_jobs_list(dls_jobs *s, const char *after, int limit,
                  dls_job_info *out, int *n, int *more)
{
    *n = 0;
    *more = 0;
    pthread_mutex_lock(&s->mu);
    size_t start = 0;
    if (after != NULL) {
        job *a = dls_id_valid(after) ? find(s, after) : NULL;
        if (a == NULL) {
            pthread_mutex_unlock(&s->mu);
            return DL_EINPUT;
        }
        start = seq_lower_bound(s, a->info.seq) + 1;
    }
    size_t i = start;
    for (; i < s->n && *n < limit; i++)
        snapshot(s, s->by_seq[i], &out[(*n)++]);
    *more = i < s->n;
    pthread_mutex_unlock(&s->mu);
    return DL_OK;
}

void dls_jobs_counts(dls_jobs *s, int64_t counts[DLS_N_STATES])
{
    memset(counts, 0, DLS_N_STATES * sizeof counts[0]);
    pthread_mutex_lock(&s->mu);
    for (size_t i = 0; i < s->n; i++)
        counts[s->by_seq[i]->info.state]++;
    pthread_mutex_unlock(&s->mu);
}

int dls_jobs_queue_full(dls_jobs *s)
{
    pthread_mutex_lock(&s->mu);
    int full = s->queued + s->reserved >= s->queue_cap;
    pthread_mutex_unlock(&s->mu);
    return full;
}

/* ---- supervisor transitions ---- */

int dls_jobs_take_next(dls_jobs *s, dls_job_info *out, dl_err *err)
{
    pthread_mutex_lock(&s->mu);
    job *j = s->qhead;
    if (j != NULL) {
        dequeue(s, j);
        j->info.state = DLS_RUNNING;
        j->info.started = dls_now();
        j->info.attempts++;
        j->info.phase[0] = '\0';
        j->info.progress = 0;
        *out = j->info;
    }
    pthread_mutex_unlock(&s->mu);
    if (j == NULL)
        return 0;
    /* Only the supervisor writes this job's files from now on, so the
     * write can happen outside the lock. Not synced: lost, it leaves the
     * job "queued" on disk, and a queued or running job runs again after a
     * restart either way; only the attempt count would be off. */
    int rc = write_status(s, out, DLS_SYNC_NONE, err);
    return rc == DL_OK ? 1 : rc;
}

void dls_jobs_progress(dls_jobs *s, const char *id, const char *phase,
                       double fraction)
{
    pthread_mutex_lock(&s->mu);
    job *j = find(s, id);
    if (j != NULL && j->info.state == DLS_RUNNING) {
        snprintf(j->info.phase, sizeof j->info.phase, "%s", phase);
        j->info.progress = fraction < 0 ? 0 : (fraction > 1 ? 1 : fraction);
    }
    pthread_mutex_unlock(&s->mu);
}

void dls_jobs_set_worker(dls_jobs *s, const char *id, int pid)
{
    pthread_mutex_lock(&s->mu);
    job *j = find(s, id);
    if (j != NULL)
        j->info.worker_pid = pid;
    pthread_mutex_unlock(&s->mu);
}

int dls_jobs_finish(dls_jobs *s, const char *id, int state,
                    const dls_job_error *e, dl_err *err)
{
    dls_job_info copy;
    pthread_mutex_lock(&s->mu);
    job *j = find(s, id);
    int ok = j != NULL && !dls_state_final(j->info.state);
    if (ok) {
        if (j->info.state == DLS_QUEUED)
            dequeue(s, j);
        j->info.state = state;
        j->info.finished = dls_now();
        j->info.worker_pid = 0;
        j->info.phase[0] = '\0';
        if (e != NULL)
            j->info.error = *e;
        copy = j->info;
    }
    pthread_mutex_unlock(&s->mu);
    if (!ok)
        return dl_err_set(err, DL_EINPUT, "job %s: unknown or finished", id);
    int rc = DL_OK;
    if (e != NULL)
        rc = write_error(s, id, e, err);
    if (rc == DL_OK)
        rc = write_status(s, &copy, DLS_SYNC_ALL, err);
    if (s->listener != NULL)
        s->listener(s->listener_ctx, id, state);
    return rc;
}

int dls_jobs_remove(dls_jobs *s, const char *id, dl_err *err)
{
    char dir[PATH_MAX];
    if (dls_jobs_file(s, id, "", dir, sizeof dir) != DL_OK)
        return dl_err_set(err, DL_EINPUT, "no such job");
    pthread_mutex_lock(&s->mu);
    job *j = find(s, id);
    int ok = j != NULL && dls_state_final(j->info.state);
    if (ok)
        unindex(s, j);
    pthread_mutex_unlock(&s->mu);
    if (!ok)
        return dl_err_set(err, DL_EINPUT, "job %s: unknown or not finished",
                          id);
    free(j);
    return dls_spool_rmtree(dir, err);
}

int dls_jobs_sweep(dls_jobs *s, double now, double retention)
{
    /* In batches, so that the lock is not held across the removals. */
    enum { BATCH = 256 };
    char (*ids)[DLS_ID_LEN + 1] = malloc(BATCH * sizeof *ids);
    int removed = 0, n;
    if (ids == NULL)
        return 0;
    do {
        n = 0;
        pthread_mutex_lock(&s->mu);
        for (size_t i = 0; i < s->n && n < BATCH; i++) {
            const dls_job_info *in = &s->by_seq[i]->info;
            if (dls_state_final(in->state) && in->finished + retention < now)
                memcpy(ids[n++], in->id, DLS_ID_LEN + 1);
        }
        pthread_mutex_unlock(&s->mu);
        for (int k = 0; k < n; k++)
            removed += dls_jobs_remove(s, ids[k], NULL) == DL_OK;
    } while (n == BATCH);
    free(ids);
    return removed;
}
