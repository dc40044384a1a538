/* handlers.c: the routes of API v1 and the service endpoints. Each
 * handler runs on an MHD thread and either answers at once or parks the
 * request (stage 0 -> 1 -> 2 ...) until a callback resumes it. Nothing
 * here runs geometry or waits on a child process. */
#include "http_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "embed.h"
#include "report.h"
#include "spool.h"

/* ---- JSON of a job ---- */

static void put_time(dls_buf *b, const char *key, double t)
{
    if (t <= 0) {
        dls_buf_printf(b, ", \"%s\": null", key);
        return;
    }
    time_t s = (time_t)t;
    struct tm tm;
    gmtime_r(&s, &tm);
    char iso[40];
    strftime(iso, sizeof iso, "%Y-%m-%dT%H:%M:%S", &tm);
    dls_buf_printf(b, ", \"%s\": \"%s.%03dZ\"", key, iso,
                   (int)((t - (double)s) * 1000));
}

static void job_json(dls_buf *b, const dls_job_info *j)
{
    dls_buf_printf(b, "{\"id\": \"%s\", \"state\": \"%s\"", j->id,
                   dls_state_name(j->state));
    if (j->state == DLS_RUNNING) {
        dls_buf_puts(b, ", \"phase\": ");
        dls_buf_json_str(b, j->phase[0] ? j->phase : "starting");
        dls_buf_printf(b, ", \"progress\": %.4f, \"worker_pid\": %d",
                       j->progress, j->worker_pid);
    }
    if (j->state == DLS_QUEUED)
        dls_buf_printf(b, ", \"queue_position\": %d", j->queue_pos);
    put_time(b, "created", j->created);
    put_time(b, "started", j->started);
    put_time(b, "finished", j->finished);
    dls_buf_printf(b, ", \"attempts\": %d, \"links\": {\"self\": "
                   "\"/v1/jobs/%s\"", j->attempts, j->id);
    if (j->state == DLS_SUCCEEDED)
        dls_buf_printf(b, ", \"result\": \"/v1/jobs/%s/result\", "
                       "\"report\": \"/v1/jobs/%s/report\", \"report_svg\":"
                       " \"/v1/jobs/%s/report.svg\"", j->id, j->id, j->id);
    dls_buf_puts(b, "}");
    if (j->state == DLS_FAILED) {
        dls_problem p;
        char inst[64];
        dls_problem_set(&p, j->error.kind, "%s", j->error.detail);
        p.status = j->error.status;
        snprintf(inst, sizeof inst, "/v1/jobs/%s", j->id);
        p.instance = inst;
        dls_buf_puts(b, ", \"error\": ");
        dls_problem_json(b, &p);
    }
    dls_buf_puts(b, "}");
}

static int respond_job(dls_http_req *r, int status, const dls_job_info *j)
{
    dls_buf b;
    dls_buf_init(&b);
    job_json(&b, j);
    dls_buf_puts(&b, "\n");
    char loc[64];
    snprintf(loc, sizeof loc, "/v1/jobs/%s", j->id);
    return dls_http_respond_buf_hdr(r, status, "application/json", &b,
                                    status == 202 && !r->location[0]
                                        ? "Location" : NULL, loc);
}

/* The job's error as the response (a job that failed during ?wait). */
static int respond_job_error(dls_http_req *r, const dls_job_info *j)
{
    dls_problem p;
    char inst[64];
    dls_problem_set(&p, j->error.kind, "%s", j->error.detail);
    p.status = j->error.status;
    snprintf(inst, sizeof inst, "/v1/jobs/%s", j->id);
    p.instance = inst;
    return dls_http_respond_problem(r, &p);
}

/* Looks the {id} up; answers 404 itself (returning 0) when unknown. */
static int find_job(dls_http_req *r, dls_job_info *j, int *rc)
{
    if (!dls_id_valid(r->id) || dls_jobs_get(r->srv->jobs, r->id, j) !=
        DL_OK) {
        *rc = dls_http_problem(r, DLS_P_NOT_FOUND, "no job %.40s", r->id);
        return 0;
    }
    return 1;
}

static int job_file(dls_http_req *r, const char *id, const char *name,
                    char *path, size_t size)
{
    return dls_jobs_file(r->srv->jobs, id, name, path, size);
}

/* ---- service endpoints ---- */

static int text(dls_http_req *r, int status, const char *ctype,
                const char *s)
{
    dls_buf b;
    dls_buf_init(&b);
    dls_buf_puts(&b, s);
    return dls_http_respond_buf(r, status, ctype, &b);
}

int dls_h_healthz(dls_http_req *r)
{
    return text(r, 200, "application/json", "{\"status\": \"ok\"}\n");
}

int dls_h_readyz(dls_http_req *r)
{
    if (atomic_load(&r->srv->draining))
        return text(r, 503, "application/json",
                    "{\"status\": \"draining\"}\n");
    if (dls_jobs_queue_full(r->srv->jobs))
        return text(r, 503, "application/json",
                    "{\"status\": \"queue full\"}\n");
    return text(r, 200, "application/json", "{\"status\": \"ready\"}\n");
}

int dls_h_metrics(dls_http_req *r)
{
    dls_http *h = r->srv;
    dls_gauges g;
    memset(&g, 0, sizeof g);
    dls_jobs_counts(h->jobs, g.jobs);
    g.queue_capacity = h->cfg->queue;
    g.workers = h->cfg->workers;
    g.running = dls_pool_running(h->pool);
    g.helpers = dls_pool_helpers(h->pool);
    g.waiting = dls_waits_count(h->waits);
    dls_buf b;
    dls_buf_init(&b);
    dls_metrics_render(h->metrics, &g, &b);
    return dls_http_respond_buf(r, 200, "text/plain; version=0.0.4; "
                                "charset=utf-8", &b);
}

int dls_h_openapi(dls_http_req *r)
{
    const char *path = r->srv->cfg->openapi;
    size_t len;
    if (path == NULL && dls_openapi_embedded != NULL) {
        const char *doc = dls_openapi_embedded(&len);
        struct MHD_Response *resp = MHD_create_response_from_buffer(
            len, (void *)doc, MHD_RESPMEM_PERSISTENT);
        if (resp == NULL)
            return MHD_NO;
        MHD_add_response_header(resp, "Content-Type", "application/yaml");
        return dls_http_queue(r, 200, resp);
    }
    return dls_http_respond_file(r, 200, "application/yaml",
                                 path ? path : "api/openapi.yaml", NULL);
}

int dls_h_source(dls_http_req *r)
{
    const dls_config *c = r->srv->cfg;
    if (c->source_file != NULL)
        return dls_http_respond_file(r, 200, "application/gzip",
                                     c->source_file,
                                     "desliver-source.tar.gz");
    dls_buf b;
    dls_buf_init(&b);
    dls_buf_puts(&b, "{\"name\": \"desliver\", \"license\": "
                     "\"AGPL-3.0-or-later\", \"source\": ");
    dls_buf_json_str(&b, c->source_url);
    dls_buf_puts(&b, ", \"notice\": \"desliver links TetGen (AGPL-3.0); "
                     "users of this network service may obtain the "
                     "complete corresponding source code at the address "
                     "above.\"}\n");
    return dls_http_respond_buf(r, 200, "application/json", &b);
}

/* ---- /v1/jobs ---- */

int dls_h_list(dls_http_req *r)
{
    const char *ls = dls_http_arg(r, "limit"), *after = dls_http_arg(r,
                                                                     "after");
    int limit = ls ? atoi(ls) : 100;
    if (limit < 1 || limit > 1000)
        return dls_http_problem(r, DLS_P_BAD_REQUEST, "limit = %.20s: must "
                                "be in 1..1000", ls);
    dls_job_info *v = malloc((size_t)limit * sizeof *v);
    if (v == NULL)
        return MHD_NO;
    int n, more;
    if (dls_jobs_list(r->srv->jobs, after, limit, v, &n, &more) != DL_OK) {
        free(v);
        return dls_http_problem(r, DLS_P_BAD_REQUEST, "after = %.40s: no "
                                "such job", after);
    }
    dls_buf b;
    dls_buf_init(&b);
    dls_buf_puts(&b, "{\"jobs\": [");
    for (int i = 0; i < n; i++) {
        dls_buf_puts(&b, i ? ",\n  " : "\n  ");
        job_json(&b, &v[i]);
    }
    dls_buf_puts(&b, n ? "\n], \"next\": " : "], \"next\": ");
    if (more)
        dls_buf_printf(&b, "\"/v1/jobs?after=%s&limit=%d\"}\n", v[n - 1].id,
                       limit);
    else
        dls_buf_puts(&b, "null}\n");
    free(v);
    return dls_http_respond_buf(r, 200, "application/json", &b);
}

/* After ?wait: the result when the job succeeded, its error when it
 * failed, else (still running, or the wait ran out) the status, 202. */
static int respond_waited(dls_http_req *r, const char *id)
{
    dls_job_info j;
    char path[PATH_MAX];
    if (dls_jobs_get(r->srv->jobs, id, &j) != DL_OK)
        return dls_http_problem(r, DLS_P_NOT_FOUND, "the job was deleted");
    if (j.state == DLS_SUCCEEDED &&
        job_file(r, id, "result.json", path, sizeof path) == DL_OK)
        return dls_http_respond_file(r, 200, "application/json", path, NULL);
    if (j.state == DLS_FAILED)
        return respond_job_error(r, &j);
    return respond_job(r, j.state == DLS_CANCELED ? 200 : 202, &j);
}

static int submit_validated(dls_http_req *r)
{
    dls_http *h = r->srv;
    pthread_mutex_lock(&h->mu);
    dls_outcome o = r->outcome;
    pthread_mutex_unlock(&h->mu);
    if (o.failed)
        return dls_http_respond_problem(r, &o.problem);
    dl_err err = { 0 };
    char id[DLS_ID_LEN + 1];
    int rc = dls_jobs_create(h->jobs, r->upload, id, &err);
    if (rc == DL_ERANGE)
        return dls_http_problem(r, DLS_P_QUEUE_FULL, "%s; retry later",
                                err.msg);
    if (rc != DL_OK)
        return dls_http_problem(r, DLS_P_INTERNAL, "cannot store the job: "
                                "%s", err.msg);
    r->upload[0] = '\0';   /* the job owns the file now */
    memcpy(r->job_id, id, sizeof id);
    snprintf(r->location, sizeof r->location, "/v1/jobs/%s", id);
    dls_metrics_submitted(h->metrics);
    dls_pool_notify(h->pool);
    if (r->wait_s > 0) {
        r->stage = 2;
        return dls_http_park(r, id, r->wait_s);
    }
    dls_job_info j;
    if (dls_jobs_get(h->jobs, id, &j) != DL_OK)
        return dls_http_problem(r, DLS_P_INTERNAL, "the job vanished");
    return respond_job(r, 202, &j);
}

int dls_h_submit(dls_http_req *r)
{
    switch (r->stage) {
    case 0:
        if (r->too_big)
            return dls_http_problem(r, DLS_P_TOO_LARGE, "the body exceeds "
                                    "the limit of %llu bytes",
                                    (unsigned long long)r->srv->cfg->max_body);
        if (r->io_error || r->fd < 0)
            return dls_http_problem(r, DLS_P_INTERNAL, "cannot spool the "
                                    "request body: %s", strerror(r->io_error));
        if (r->received == 0)
            return dls_http_problem(r, DLS_P_BAD_REQUEST, "the body is "
                                    "empty; send the input JSON");
        if (dls_http_wait_param(r, &r->wait_s) < 0)
            return dls_http_problem(r, DLS_P_BAD_REQUEST, "wait: expected "
                                    "seconds, e.g. ?wait=30");
        close(r->fd);
        r->fd = -1;
        r->stage = 1;
        dls_http_suspend(r);
        if (dls_pool_validate(r->srv->pool, r->upload, dls_http_on_outcome,
                              r) != DL_OK) {
            dls_outcome o;
            memset(&o, 0, sizeof o);
            o.failed = 1;
            dls_problem_set(&o.problem, DLS_P_INTERNAL, "out of memory");
            dls_http_on_outcome(r, &o);
        }
        return MHD_YES;
    case 1:
        return submit_validated(r);
    default:
        return respond_waited(r, r->job_id);
    }
}

int dls_h_status(dls_http_req *r)
{
    dls_job_info j;
    int rc;
    if (!find_job(r, &j, &rc))
        return rc;
    if (r->stage == 0) {
        double w;
        int has = dls_http_wait_param(r, &w);
        if (has < 0)
            return dls_http_problem(r, DLS_P_BAD_REQUEST, "wait: expected "
                                    "seconds, e.g. ?wait=30");
        if (has && w > 0 && !dls_state_final(j.state)) {
            r->stage = 1;
            return dls_http_park(r, j.id, w);
        }
    }
    return respond_job(r, 200, &j);
}

int dls_h_delete(dls_http_req *r)
{
    if (r->stage == 0) {
        if (!dls_id_valid(r->id))
            return dls_http_problem(r, DLS_P_NOT_FOUND, "no job %.40s",
                                    r->id);
        r->stage = 1;
        dls_http_suspend(r);
        if (dls_pool_delete(r->srv->pool, r->id, dls_http_on_outcome, r) !=
            DL_OK) {
            dls_outcome o;
            memset(&o, 0, sizeof o);
            o.failed = 1;
            dls_problem_set(&o.problem, DLS_P_INTERNAL, "out of memory");
            dls_http_on_outcome(r, &o);
        }
        return MHD_YES;
    }
    pthread_mutex_lock(&r->srv->mu);
    dls_outcome o = r->outcome;
    pthread_mutex_unlock(&r->srv->mu);
    if (o.failed)
        return dls_http_respond_problem(r, &o.problem);
    if (o.code == 204)
        return dls_http_respond_empty(r, 204);
    dls_job_info j;
    if (dls_jobs_get(r->srv->jobs, r->id, &j) != DL_OK)
        return dls_http_respond_empty(r, 204);
    return respond_job(r, 200, &j);
}

/* ---- results and reports ---- */

static const struct {
    const char *fmt, *ctype;
} formats[] = {
    { "vtu", "application/vnd.vtk.vtu+xml" },   /* VTK XML unstructured */
    { "node", "text/plain; charset=utf-8" },    /* TetGen points */
    { "ele", "text/plain; charset=utf-8" },     /* TetGen tetrahedra */
};

/* 409 with the reason a job has no result (yet). */
static int not_ready(dls_http_req *r, const dls_job_info *j)
{
    if (j->state == DLS_FAILED)
        return dls_http_problem(r, DLS_P_NOT_READY, "job %s failed: %s",
                                j->id, j->error.detail);
    return dls_http_problem(r, DLS_P_NOT_READY, "job %s is %s; poll "
                            "/v1/jobs/%s until it has succeeded", j->id,
                            dls_state_name(j->state), j->id);
}

static int result_exported(dls_http_req *r)
{
    pthread_mutex_lock(&r->srv->mu);
    dls_outcome o = r->outcome;
    pthread_mutex_unlock(&r->srv->mu);
    if (o.failed)
        return dls_http_respond_problem(r, &o.problem);
    const char *fmt = dls_http_arg(r, "format");
    for (size_t i = 0; i < sizeof formats / sizeof formats[0]; i++)
        if (strcmp(fmt, formats[i].fmt) == 0) {
            char name[64];
            snprintf(name, sizeof name, "%s.%s", r->id, fmt);
            return dls_http_respond_file(r, 200, formats[i].ctype, o.file,
                                         name);
        }
    return dls_http_problem(r, DLS_P_INTERNAL, "format vanished");
}

int dls_h_result(dls_http_req *r)
{
    if (r->stage == 1)
        return result_exported(r);
    dls_job_info j;
    char path[PATH_MAX];
    int rc;
    if (!find_job(r, &j, &rc))
        return rc;
    if (j.state != DLS_SUCCEEDED)
        return not_ready(r, &j);
    const char *fmt = dls_http_arg(r, "format");
    if (fmt == NULL || strcmp(fmt, "json") == 0) {
        if (job_file(r, j.id, "result.json", path, sizeof path) != DL_OK)
            return MHD_NO;
        return dls_http_respond_file(r, 200, "application/json", path, NULL);
    }
    for (size_t i = 0; i < sizeof formats / sizeof formats[0]; i++) {
        if (strcmp(fmt, formats[i].fmt) != 0)
            continue;
        r->stage = 1;
        dls_http_suspend(r);
        if (dls_pool_export(r->srv->pool, j.id, fmt, dls_http_on_outcome,
                            r) != DL_OK) {
            dls_outcome o;
            memset(&o, 0, sizeof o);
            o.failed = 1;
            dls_problem_set(&o.problem, DLS_P_INTERNAL, "out of memory");
            dls_http_on_outcome(r, &o);
        }
        return MHD_YES;
    }
    return dls_http_problem(r, DLS_P_BAD_REQUEST, "format = %.20s: expected "
                            "json, vtu, node or ele", fmt);
}

int dls_h_report(dls_http_req *r)
{
    dls_job_info j;
    char path[PATH_MAX];
    int rc;
    if (!find_job(r, &j, &rc))
        return rc;
    if (j.state != DLS_SUCCEEDED)
        return not_ready(r, &j);
    if (job_file(r, j.id, "report.json", path, sizeof path) != DL_OK)
        return MHD_NO;
    return dls_http_respond_file(r, 200, "application/json", path, NULL);
}

int dls_h_report_svg(dls_http_req *r)
{
    dls_job_info j;
    char path[PATH_MAX], *text;
    size_t len;
    int rc;
    if (!find_job(r, &j, &rc))
        return rc;
    if (j.state != DLS_SUCCEEDED)
        return not_ready(r, &j);
    dl_err err = { 0 };
    if (job_file(r, j.id, "report.json", path, sizeof path) != DL_OK ||
        dls_spool_read(path, (size_t)16 << 20, &text, &len, &err) != DL_OK)
        return dls_http_problem(r, DLS_P_NOT_FOUND, "no report: %s",
                                err.msg);
    dls_buf b;
    dls_buf_init(&b);
    rc = dls_report_svg(text, len, j.id, &b, &err);
    free(text);
    if (rc != DL_OK) {
        dls_buf_free(&b);
        return dls_http_problem(r, DLS_P_INTERNAL, "cannot draw the report: "
                                "%s", err.msg);
    }
    return dls_http_respond_buf(r, 200, "image/svg+xml", &b);
}
