/* test_server_jobs.c: the spool's atomic files and the job store: FIFO
 * order, state transitions, queue capacity, paging, and recovery after a
 * "crash" (the store freed without any shutdown, then reopened from the
 * files alone). */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "jobs.h"
#include "problem.h"
#include "spool.h"
#include "testhelp.h"

static char root[64];

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d != NULL && (e = readdir(d)) != NULL)
        n += e->d_name[0] != '.';
    if (d)
        closedir(d);
    return n;
}

static int hidden_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d != NULL && (e = readdir(d)) != NULL)
        n += e->d_name[0] == '.' && strcmp(e->d_name, ".") &&
             strcmp(e->d_name, "..");
    if (d)
        closedir(d);
    return n;
}

static void test_spool(void)
{
    char dir[128], path[160], *data;
    size_t len;
    snprintf(dir, sizeof dir, "%s/files", root);
    CHECK(dls_spool_mkdir(dir, NULL) == DL_OK, "mkdir");
    CHECK(dls_spool_mkdir(dir, NULL) == DL_OK, "mkdir again");
    CHECK(dls_spool_write(dir, "a.json", "{\"x\": 1}", 8, DLS_SYNC_ALL,
                          NULL) == DL_OK,
          "write");
    CHECK(dls_spool_write(dir, "a.json", "{\"x\": 22}", 9, DLS_SYNC_NONE,
                          NULL) == DL_OK,
          "overwrite");
    snprintf(path, sizeof path, "%s/a.json", dir);
    CHECK(dls_spool_read(path, 100, &data, &len, NULL) == DL_OK && len == 9 &&
          strcmp(data, "{\"x\": 22}") == 0, "read back");
    free(data);
    CHECK(hidden_entries(dir) == 0, "no temporary file left behind");
    dl_err err = { 0 };
    CHECK(dls_spool_read(path, 4, &data, &len, &err) == DL_ERANGE,
          "size limit");
    snprintf(path, sizeof path, "%s/none", dir);
    CHECK(dls_spool_read(path, 4, &data, &len, NULL) == DL_EIO, "missing");
    snprintf(path, sizeof path, "%s/sub", dir);
    mkdir(path, 0700);
    snprintf(path, sizeof path, "%s/sub/deeper", dir);
    mkdir(path, 0700);
    snprintf(path, sizeof path, "%s/sub/deeper/f", dir);
    FILE *f = fopen(path, "w");
    if (f)
        fclose(f);
    snprintf(path, sizeof path, "%s/link", dir);
    CHECK(symlink("/etc", path) == 0, "symlink");
    CHECK(dls_spool_rmtree(dir, NULL) == DL_OK, "rmtree");
    CHECK(access(dir, F_OK) != 0 && access("/etc/passwd", F_OK) == 0,
          "removed, links not followed");
    CHECK(dls_spool_rmtree(dir, NULL) == DL_OK, "rmtree of nothing");
    char big[300];
    memset(big, 'a', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    char small[16];
    CHECK(dls_path(small, sizeof small, NULL, "%s", big) == DL_ERANGE,
          "dls_path refuses to truncate");
}

/* An upload as the HTTP layer leaves it: a file in SPOOL/tmp. */
static int upload(dls_jobs *s, const char *text, char *path, size_t size)
{
    snprintf(path, size, "%s/upload-XXXXXX", dls_jobs_tmpdir(s));
    int fd = mkstemp(path);
    if (fd < 0)
        return -1;
    ssize_t n = write(fd, text, strlen(text));
    close(fd);
    return n == (ssize_t)strlen(text) ? 0 : -1;
}

static int create(dls_jobs *s, char id[DLS_ID_LEN + 1])
{
    char up[256];
    if (upload(s, "{\"points\": []}", up, sizeof up) != 0)
        return DL_EIO;
    int rc = dls_jobs_create(s, up, id, NULL);
    if (rc != DL_OK)
        unlink(up);
    return rc;
}

static void test_store(const char *spool)
{
    dls_jobs *s;
    dl_err err = { 0 };
    CHECK(dls_jobs_open(spool, 4, &s, &err) == DL_OK, "open: %s", err.msg);
    if (s == NULL)
        return;
    char ids[5][DLS_ID_LEN + 1];
    for (int i = 0; i < 4; i++)
        CHECK(create(s, ids[i]) == DL_OK, "create %d", i);
    CHECK(dls_jobs_queue_full(s), "queue full at 4");
    char up[256];
    CHECK(upload(s, "{}", up, sizeof up) == 0, "upload");
    CHECK(dls_jobs_create(s, up, ids[4], NULL) == DL_ERANGE, "fifth refused");
    CHECK(access(up, F_OK) == 0, "a refused upload stays with its owner");
    unlink(up);
    dls_job_info j;
    CHECK(dls_jobs_get(s, ids[2], &j) == DL_OK && j.state == DLS_QUEUED &&
          j.queue_pos == 3, "third in line: %d", j.queue_pos);
    char path[256];
    dls_jobs_file(s, ids[0], "input.json", path, sizeof path);
    CHECK(access(path, R_OK) == 0, "input moved into the job");
    CHECK(dls_jobs_take_next(s, &j, NULL) == 1 &&
          strcmp(j.id, ids[0]) == 0 && j.state == DLS_RUNNING &&
          j.attempts == 1, "FIFO: first taken first");
    CHECK(!dls_jobs_queue_full(s), "a slot freed");
    dls_jobs_progress(s, ids[0], "repair", 0.5);
    dls_jobs_set_worker(s, ids[0], 4242);
    CHECK(dls_jobs_get(s, ids[0], &j) == DL_OK && j.worker_pid == 4242 &&
          strcmp(j.phase, "repair") == 0 && j.progress == 0.5, "progress");
    CHECK(dls_jobs_take_next(s, &j, NULL) == 1 && strcmp(j.id, ids[1]) == 0,
          "second");
    dls_job_error e = { DLS_P_WORKER_CRASHED, 0, "worker killed" };
    CHECK(dls_jobs_finish(s, ids[1], DLS_FAILED, &e, NULL) == DL_OK, "fail");
    CHECK(dls_jobs_finish(s, ids[1], DLS_SUCCEEDED, NULL, NULL) != DL_OK,
          "final states are final");
    CHECK(dls_jobs_finish(s, ids[3], DLS_CANCELED, NULL, NULL) == DL_OK,
          "cancel a queued job");
    dls_job_info v[8];
    int n, more;
    CHECK(dls_jobs_list(s, NULL, 2, v, &n, &more) == DL_OK && n == 2 &&
          more && strcmp(v[0].id, ids[0]) == 0, "page 1");
    CHECK(dls_jobs_list(s, v[1].id, 8, v, &n, &more) == DL_OK && n == 2 &&
          !more && strcmp(v[0].id, ids[2]) == 0, "page 2");
    CHECK(dls_jobs_list(s, "0123456789abcdef0123456789abcdef", 8, v, &n,
                        &more) == DL_EINPUT, "unknown after");
    int64_t counts[DLS_N_STATES];
    dls_jobs_counts(s, counts);
    CHECK(counts[DLS_QUEUED] == 1 && counts[DLS_RUNNING] == 1 &&
          counts[DLS_FAILED] == 1 && counts[DLS_CANCELED] == 1, "counts");
    /* Crash: no finish for the running job, no shutdown. */
    dls_jobs_free(s);
    CHECK(dls_jobs_open(spool, 4, &s, &err) == DL_OK, "reopen: %s", err.msg);
    if (s == NULL)
        return;
    CHECK(dls_jobs_get(s, ids[0], &j) == DL_OK && j.state == DLS_QUEUED &&
          j.queue_pos == 1, "running job queued again, first");
    CHECK(dls_jobs_get(s, ids[2], &j) == DL_OK && j.queue_pos == 2,
          "queued job kept its place");
    CHECK(dls_jobs_get(s, ids[1], &j) == DL_OK && j.state == DLS_FAILED &&
          j.error.kind == DLS_P_WORKER_CRASHED &&
          strcmp(j.error.detail, "worker killed") == 0, "failure kept");
    CHECK(dls_jobs_get(s, ids[3], &j) == DL_OK && j.state == DLS_CANCELED,
          "cancel kept");
    CHECK(dls_jobs_take_next(s, &j, NULL) == 1 && strcmp(j.id, ids[0]) == 0
          && j.attempts == 2, "attempts counted across restarts");
    char id5[DLS_ID_LEN + 1];
    CHECK(create(s, id5) == DL_OK, "create after restart");
    CHECK(dls_jobs_list(s, NULL, 8, v, &n, &more) == DL_OK && n == 5 &&
          strcmp(v[4].id, id5) == 0, "new job last (seq continues)");
    CHECK(dls_jobs_remove(s, ids[2], NULL) != DL_OK, "queued: not removed");
    CHECK(dls_jobs_remove(s, ids[1], NULL) == DL_OK, "finished: removed");
    dls_jobs_file(s, ids[1], "", path, sizeof path);
    CHECK(access(path, F_OK) != 0, "its directory is gone");
    CHECK(dls_jobs_get(s, ids[1], &j) == DL_EINPUT, "and the job");
    CHECK(dls_jobs_sweep(s, dls_now() + 10, 100) == 0, "retention not due");
    CHECK(dls_jobs_sweep(s, dls_now() + 200, 100) == 1, "canceled swept");
    CHECK(dls_jobs_get(s, ids[0], &j) == DL_OK, "running job not swept");
    CHECK(dls_jobs_file(s, "../etc", "x", path, sizeof path) != DL_OK,
          "paths only from valid ids");
    dls_jobs_free(s);
}

static void test_recovery_edges(const char *spool)
{
    char path[256];
    /* A creation interrupted before status.json: dropped at open. */
    snprintf(path, sizeof path, "%s/jobs/00000000000000000000000000000001",
             spool);
    mkdir(path, 0700);
    /* A foreign directory: left alone. */
    snprintf(path, sizeof path, "%s/jobs/not-a-job", spool);
    mkdir(path, 0700);
    /* A stale upload: removed. */
    snprintf(path, sizeof path, "%s/tmp/upload-stale", spool);
    FILE *f = fopen(path, "w");
    if (f)
        fclose(f);
    dls_jobs *s;
    CHECK(dls_jobs_open(spool, 4, &s, NULL) == DL_OK, "open");
    snprintf(path, sizeof path, "%s/jobs/00000000000000000000000000000001",
             spool);
    CHECK(access(path, F_OK) != 0, "half-created job dropped");
    snprintf(path, sizeof path, "%s/jobs/not-a-job", spool);
    CHECK(access(path, F_OK) == 0, "foreign entry kept");
    snprintf(path, sizeof path, "%s/tmp", spool);
    CHECK(count_entries(path) == 0, "stale uploads removed");
    dls_jobs_free(s);
}

int main(void)
{
    snprintf(root, sizeof root, "/tmp/test_server_jobs.XXXXXX");
    if (mkdtemp(root) == NULL) {
        perror("mkdtemp");
        return 1;
    }
    test_spool();
    char spool[128];
    snprintf(spool, sizeof spool, "%s/spool", root);
    test_store(spool);
    test_recovery_edges(spool);
    dls_spool_rmtree(root, NULL);
    TEST_REPORT("test_server_jobs");
}
