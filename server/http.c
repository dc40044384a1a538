/* http.c: the libmicrohttpd daemon, the route table, the checks that run
 * before any handler (route, authentication, body size and type) and the
 * response helpers. See http.h.
 * DESIGN: MHD calls the access handler first when the headers are in
 * (early checks, may answer 401/404/405/413/415/503 without reading the
 * body), then once per body chunk (spooled to SPOOL/tmp), then with no
 * data once the body is complete (the route's handler). A parked request
 * is resumed by a callback and its handler is called again, with
 * r->stage telling it where it was. */
#include "http_internal.h"

#include <arpa/inet.h>
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "spool.h"

static const dls_route routes[] = {
    { "GET", "/healthz", dls_h_healthz, 0 },
    { "GET", "/readyz", dls_h_readyz, 0 },
    { "GET", "/metrics", dls_h_metrics, 0 },
    { "GET", "/v1/openapi.yaml", dls_h_openapi, 0 },
    { "GET", "/v1/source", dls_h_source, 0 },
    { "GET", "/v1/jobs", dls_h_list, 0 },
    { "POST", "/v1/jobs", dls_h_submit, 1 },
    { "GET", "/v1/jobs/{id}", dls_h_status, 0 },
    { "DELETE", "/v1/jobs/{id}", dls_h_delete, 0 },
    { "GET", "/v1/jobs/{id}/result", dls_h_result, 0 },
    { "GET", "/v1/jobs/{id}/report", dls_h_report, 0 },
    { "GET", "/v1/jobs/{id}/report.svg", dls_h_report_svg, 0 },
};
#define N_ROUTES (int)(sizeof routes / sizeof routes[0])

static const char *const route_names[N_ROUTES] = {
    "/healthz", "/readyz", "/metrics", "/v1/openapi.yaml", "/v1/source",
    "/v1/jobs", "/v1/jobs", "/v1/jobs/{id}", "/v1/jobs/{id}",
    "/v1/jobs/{id}/result", "/v1/jobs/{id}/report",
    "/v1/jobs/{id}/report.svg",
};

const char *const *dls_http_route_names(int *n)
{
    *n = N_ROUTES;
    return route_names;
}

static double mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ---- responses ---- */

int dls_http_queue(dls_http_req *r, int status, struct MHD_Response *resp)
{
    if (resp == NULL)
        return MHD_NO;
    MHD_add_response_header(resp, "Link", "</v1/source>; rel=\"source\"");
    if (r->location[0] != '\0')
        MHD_add_response_header(resp, "Location", r->location);
    int ok = MHD_queue_response(r->conn, (unsigned)status, resp);
    MHD_destroy_response(resp);
    if (ok == MHD_YES) {
        r->responded = 1;
        r->status = status;
    }
    return ok;
}

int dls_http_respond_buf(dls_http_req *r, int status, const char *ctype,
                         dls_buf *b)
{
    return dls_http_respond_buf_hdr(r, status, ctype, b, NULL, NULL);
}

int dls_http_respond_buf_hdr(dls_http_req *r, int status, const char *ctype,
                             dls_buf *b, const char *name, const char *value)
{
    size_t len;
    char *data = dls_buf_steal(b, &len);
    if (data == NULL)
        return MHD_NO;
    struct MHD_Response *resp = MHD_create_response_from_buffer(
        len, data, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(data);
        return MHD_NO;
    }
    MHD_add_response_header(resp, "Content-Type", ctype);
    if (name != NULL)
        MHD_add_response_header(resp, name, value);
    return dls_http_queue(r, status, resp);
}

int dls_http_respond_empty(dls_http_req *r, int status)
{
    struct MHD_Response *resp = MHD_create_response_from_buffer(
        0, NULL, MHD_RESPMEM_PERSISTENT);
    return dls_http_queue(r, status, resp);
}

int dls_http_respond_file(dls_http_req *r, int status, const char *ctype,
                          const char *path, const char *download_name)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat st;
    if (fd < 0 || fstat(fd, &st) != 0) {
        if (fd >= 0)
            close(fd);
        return dls_http_problem(r, DLS_P_NOT_FOUND, "%s is not available",
                                strrchr(path, '/') ? strrchr(path, '/') + 1
                                                   : path);
    }
    /* MHD owns fd from here and closes it with the response. */
    struct MHD_Response *resp = MHD_create_response_from_fd64(
        (uint64_t)st.st_size, fd);
    if (resp == NULL) {
        close(fd);
        return MHD_NO;
    }
    MHD_add_response_header(resp, "Content-Type", ctype);
    if (download_name != NULL) {
        char cd[128];
        snprintf(cd, sizeof cd, "attachment; filename=\"%s\"",
                 download_name);
        MHD_add_response_header(resp, "Content-Disposition", cd);
    }
    return dls_http_queue(r, status, resp);
}

int dls_http_respond_problem(dls_http_req *r, const dls_problem *p)
{
    dls_problem q = *p;
    if (q.instance == NULL)
        q.instance = r->path;
    int status = q.status ? q.status : dls_problem_status(q.kind);
    dls_buf b;
    dls_buf_init(&b);
    dls_problem_json(&b, &q);
    dls_buf_puts(&b, "\n");
    size_t len;
    char *data = dls_buf_steal(&b, &len);
    if (data == NULL)
        return MHD_NO;
    struct MHD_Response *resp = MHD_create_response_from_buffer(
        len, data, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(data);
        return MHD_NO;
    }
    MHD_add_response_header(resp, "Content-Type",
                            "application/problem+json");
    if (status == 401)
        MHD_add_response_header(resp, "WWW-Authenticate",
                                "Bearer realm=\"desliver\"");
    if (status == 503)
        MHD_add_response_header(resp, "Retry-After",
                                q.kind == DLS_P_QUEUE_FULL ? "5" : "30");
    return dls_http_queue(r, status, resp);
}

int dls_http_problem(dls_http_req *r, int kind, const char *fmt, ...)
{
    dls_problem p;
    dls_problem_set(&p, kind, "%s", "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p.detail, sizeof p.detail, fmt, ap);
    va_end(ap);
    return dls_http_respond_problem(r, &p);
}

static int method_not_allowed(dls_http_req *r, const char *allow)
{
    dls_problem p;
    dls_problem_set(&p, DLS_P_METHOD, "%s is not allowed on %s; allowed: "
                    "%s", r->method, r->path, allow);
    p.instance = r->path;
    dls_buf b;
    dls_buf_init(&b);
    dls_problem_json(&b, &p);
    dls_buf_puts(&b, "\n");
    size_t len;
    char *data = dls_buf_steal(&b, &len);
    struct MHD_Response *resp = data ? MHD_create_response_from_buffer(
        len, data, MHD_RESPMEM_MUST_FREE) : NULL;
    if (resp == NULL) {
        free(data);
        return MHD_NO;
    }
    MHD_add_response_header(resp, "Content-Type",
                            "application/problem+json");
    MHD_add_response_header(resp, "Allow", allow);
    return dls_http_queue(r, 405, resp);
}

/* ---- lookups ---- */

const char *dls_http_header(dls_http_req *r, const char *name)
{
    return MHD_lookup_connection_value(r->conn, MHD_HEADER_KIND, name);
}

const char *dls_http_arg(dls_http_req *r, const char *name)
{
    return MHD_lookup_connection_value(r->conn, MHD_GET_ARGUMENT_KIND, name);
}

static int parse_wait(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || !(v >= 0 && v <= 1e7))
        return -1;
    while (*end == ' ')
        end++;
    if (*end != '\0' && *end != ',' && *end != ';')
        return -1;
    *out = v;
    return 1;
}

int dls_http_wait_param(dls_http_req *r, double *seconds)
{
    *seconds = 0;
    const char *q = dls_http_arg(r, "wait");
    int rc = 0;
    if (q != NULL) {
        rc = parse_wait(q, seconds);
    } else {
        const char *pref = dls_http_header(r, "Prefer");
        const char *w = pref ? strstr(pref, "wait=") : NULL;
        if (w != NULL)
            rc = parse_wait(w + 5, seconds);
    }
    if (rc == 1 && *seconds > r->srv->cfg->max_wait)
        *seconds = r->srv->cfg->max_wait;
    return rc;
}

/* ---- parking ---- */

void dls_http_suspend(dls_http_req *r)
{
    r->is_parked = 1;
    atomic_fetch_add(&r->srv->parked, 1);
    MHD_suspend_connection(r->conn);
}

void dls_http_on_outcome(void *ctx, const dls_outcome *o)
{
    dls_http_req *r = ctx;
    pthread_mutex_lock(&r->srv->mu);
    r->outcome = *o;
    pthread_mutex_unlock(&r->srv->mu);
    MHD_resume_connection(r->conn);
}

void dls_http_on_wake(void *ctx, int reason)
{
    dls_http_req *r = ctx;
    pthread_mutex_lock(&r->srv->mu);
    r->wake = reason;
    pthread_mutex_unlock(&r->srv->mu);
    MHD_resume_connection(r->conn);
}

int dls_http_park(dls_http_req *r, const char *id, double seconds)
{
    dls_http_suspend(r);
    if (dls_waits_add(r->srv->waits, id, seconds, dls_http_on_wake, r) !=
        DL_OK) {
        dls_http_on_wake(r, DLS_WAKE_TIMEOUT);
        return MHD_YES;
    }
    /* The job may have finished before the waiter was registered: then
     * nobody else would fire it. */
    dls_job_info job;
    if (dls_jobs_get(r->srv->jobs, id, &job) != DL_OK ||
        dls_state_final(job.state))
        dls_waits_fire(r->srv->waits, id);
    return MHD_YES;
}

/* ---- checks before the body ---- */

/* Constant time in the token's content: every byte is compared. */
static int token_ok(const dls_http *h, const char *auth)
{
    if (auth == NULL || strncasecmp(auth, "Bearer ", 7) != 0)
        return 0;
    const char *t = auth + 7;
    while (*t == ' ')
        t++;
    size_t n = strlen(t);
    while (n > 0 && (t[n - 1] == ' ' || t[n - 1] == '\t'))
        n--;
    unsigned diff = (unsigned)(n != h->token_len);
    for (size_t i = 0; i < h->token_len; i++)
        diff |= (unsigned char)h->token[i] ^
                (unsigned char)(i < n ? t[i] : 0);
    return diff == 0;
}

/* JSON, or no type, or curl's default for --data (the body decides). */
static int media_type_ok(const char *ct)
{
    if (ct == NULL)
        return 1;
    while (*ct == ' ')
        ct++;
    size_t n = strcspn(ct, "; ");
    static const char *const ok[] = {
        "application/json", "application/x-www-form-urlencoded",
        "text/json",
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
        if (n == strlen(ok[i]) && strncasecmp(ct, ok[i], n) == 0)
            return 1;
    /* application/<anything>+json */
    return n > 17 && strncasecmp(ct, "application/", 12) == 0 &&
           strncasecmp(ct + n - 5, "+json", 5) == 0;
}

static int open_upload(dls_http_req *r)
{
    if (dls_path(r->upload, sizeof r->upload, NULL, "%s/upload-XXXXXX",
                 dls_jobs_tmpdir(r->srv->jobs)) != DL_OK)
        return -1;
    r->fd = mkostemp(r->upload, O_CLOEXEC);
    if (r->fd < 0)
        r->upload[0] = '\0';
    return r->fd < 0 ? -1 : 0;
}

static int body_checks(dls_http_req *r)
{
    dls_http *h = r->srv;
    const char *cl = dls_http_header(r, "Content-Length");
    if (atomic_load(&h->draining))
        return dls_http_problem(r, DLS_P_SHUTTING_DOWN, "the service is "
                                "shutting down; retry later");
    if (cl != NULL && strtoull(cl, NULL, 10) > h->cfg->max_body)
        return dls_http_problem(r, DLS_P_TOO_LARGE, "Content-Length %s "
                                "exceeds the limit of %llu bytes", cl,
                                (unsigned long long)h->cfg->max_body);
    const char *ct = dls_http_header(r, "Content-Type");
    if (!media_type_ok(ct))
        return dls_http_problem(r, DLS_P_MEDIA_TYPE, "Content-Type %.100s "
                                "is not supported; send application/json",
                                ct);
    if (dls_jobs_queue_full(h->jobs))
        return dls_http_problem(r, DLS_P_QUEUE_FULL, "the queue holds %d "
                                "jobs; retry later", h->cfg->queue);
    if (open_upload(r) != 0)
        return dls_http_problem(r, DLS_P_INTERNAL, "cannot spool the "
                                "request body: %s", strerror(errno));
    return MHD_YES;
}

static int first_call(dls_http_req *r, const char *url)
{
    dls_http *h = r->srv;
    snprintf(r->path, sizeof r->path, "%s", url);
    int v1 = strncmp(url, "/v1/", 4) == 0 || strcmp(url, "/v1") == 0;
    if (v1 && h->token != NULL &&
        !token_ok(h, dls_http_header(r, "Authorization")))
        return dls_http_problem(r, DLS_P_UNAUTHORIZED, "this service "
                                "needs 'Authorization: Bearer TOKEN'");
    char allow[64];
    r->route = dls_route_match(routes, N_ROUTES, r->method, url, r->id,
                               sizeof r->id, allow, sizeof allow);
    if (r->route == DLS_ROUTE_METHOD) {
        r->route = -1;
        return method_not_allowed(r, allow);
    }
    if (r->route < 0)
        return dls_http_problem(r, DLS_P_NOT_FOUND, "no route for %.200s",
                                url);
    if (routes[r->route].takes_body)
        return body_checks(r);
    return MHD_YES;
}

/* A body chunk: spooled for POST /v1/jobs, dropped elsewhere. Past the
 * limit (a chunked body has no Content-Length) the rest is read and
 * dropped up to a bound, then the connection is closed. */
static int body_chunk(dls_http_req *r, const char *data, size_t size)
{
    r->received += size;
    if (r->fd < 0)
        return r->received > ((uint64_t)1 << 20) + 2 * r->srv->cfg->max_body
                   ? MHD_NO : MHD_YES;
    if (r->received > r->srv->cfg->max_body) {
        r->too_big = 1;
        close(r->fd);
        r->fd = -1;
        unlink(r->upload);
        r->upload[0] = '\0';
        return MHD_YES;
    }
    while (size > 0 && !r->io_error) {
        ssize_t n = write(r->fd, data, size);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            r->io_error = errno;
        else {
            data += n;
            size -= (size_t)n;
        }
    }
    return MHD_YES;
}

/* ---- the MHD callbacks ---- */

static enum MHD_Result on_request(void *cls, struct MHD_Connection *conn,
                                  const char *url, const char *method,
                                  const char *version, const char *data,
                                  size_t *size, void **con_cls)
{
    (void)version;
    dls_http_req *r = *con_cls;
    if (r == NULL) {
        r = calloc(1, sizeof *r);
        if (r == NULL)
            return MHD_NO;
        r->srv = cls;
        r->conn = conn;
        r->fd = -1;
        r->route = -1;
        r->t0 = mono();
        snprintf(r->method, sizeof r->method, "%s", method);
        *con_cls = r;
        return (enum MHD_Result)first_call(r, url);
    }
    if (r->is_parked) {
        r->is_parked = 0;
        atomic_fetch_sub(&r->srv->parked, 1);
    }
    if (*size > 0) {
        int rc = r->responded ? MHD_YES : body_chunk(r, data, *size);
        *size = 0;
        return (enum MHD_Result)rc;
    }
    if (r->responded)
        return MHD_YES;
    if (r->route < 0)
        return MHD_NO;
    return (enum MHD_Result)routes[r->route].handler(r);
}

static void on_completed(void *cls, struct MHD_Connection *conn,
                         void **con_cls, enum MHD_RequestTerminationCode toe)
{
    (void)conn;
    dls_http *h = cls;
    dls_http_req *r = *con_cls;
    if (r == NULL)
        return;
    *con_cls = NULL;
    if (r->is_parked)   /* closed while parked (at shutdown) */
        atomic_fetch_sub(&h->parked, 1);
    if (r->responded)
        dls_metrics_request(h->metrics, r->route, r->method, r->status);
    if (h->cfg->verbose)
        fprintf(stderr, "desliver serve: %s %s %d%s %.1f ms\n", r->method,
                r->path, r->status,
                toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? ""
                                                           : " (aborted)",
                (mono() - r->t0) * 1e3);
    if (r->fd >= 0)
        close(r->fd);
    if (r->upload[0] != '\0')
        unlink(r->upload);
    free(r);
}

/* ---- lifetime ---- */

static int read_secret(const char *path, char **out, size_t *len,
                       dl_err *err)
{
    size_t n;
    int rc = dls_spool_read(path, 1 << 20, out, &n, err);
    if (rc != DL_OK)
        return rc;
    while (n > 0 && isspace((unsigned char)(*out)[n - 1]))
        (*out)[--n] = '\0';
    if (len)
        *len = n;
    if (n == 0) {
        free(*out);
        *out = NULL;
        return dl_err_set(err, DL_EINPUT, "%s is empty", path);
    }
    return DL_OK;
}

static int make_addr(const dls_config *cfg, struct sockaddr_storage *ss,
                     int *v6, dl_err *err)
{
    memset(ss, 0, sizeof *ss);
    struct sockaddr_in *a4 = (struct sockaddr_in *)ss;
    struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)ss;
    *v6 = strchr(cfg->listen_host, ':') != NULL;
    if (*v6) {
        a6->sin6_family = AF_INET6;
        a6->sin6_port = htons((uint16_t)cfg->listen_port);
        if (inet_pton(AF_INET6, cfg->listen_host, &a6->sin6_addr) == 1)
            return DL_OK;
    } else {
        a4->sin_family = AF_INET;
        a4->sin_port = htons((uint16_t)cfg->listen_port);
        if (inet_pton(AF_INET, cfg->listen_host, &a4->sin_addr) == 1)
            return DL_OK;
    }
    return dl_err_set(err, DL_EINPUT, "--listen %s: not a numeric address",
                      cfg->listen_host);
}

static struct MHD_Daemon *start_daemon(dls_http *h, dl_err *err)
{
    struct sockaddr_storage ss;
    int v6;
    if (make_addr(h->cfg, &ss, &v6, err) != DL_OK)
        return NULL;
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD |
                     MHD_ALLOW_SUSPEND_RESUME | MHD_USE_ERROR_LOG;
    if (MHD_is_feature_supported(MHD_FEATURE_EPOLL) == MHD_YES)
        flags |= MHD_USE_EPOLL;
    if (v6)
        flags |= MHD_USE_IPv6;
    if (h->tls_cert != NULL)
        flags |= MHD_USE_TLS;
    struct MHD_OptionItem tls[] = {
        { MHD_OPTION_HTTPS_MEM_CERT, 0, h->tls_cert },
        { MHD_OPTION_HTTPS_MEM_KEY, 0, h->tls_key },
        { MHD_OPTION_END, 0, NULL },
    };
    struct MHD_OptionItem none[] = { { MHD_OPTION_END, 0, NULL } };
    struct MHD_Daemon *d = MHD_start_daemon(
        flags, 0, NULL, NULL, on_request, h,
        MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&ss,
        MHD_OPTION_THREAD_POOL_SIZE, (unsigned)h->cfg->http_threads,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)h->cfg->max_connections,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)h->cfg->idle_timeout,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)64 * 1024,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, h,
        MHD_OPTION_ARRAY, h->tls_cert ? tls : none,
        MHD_OPTION_END);
    if (d == NULL)
        dl_err_set(err, DL_EIO, "cannot listen on %s:%d%s", h->cfg->listen_host,
                   h->cfg->listen_port, h->tls_cert ? " (TLS)" : "");
    return d;
}

static int load_files(dls_http *h, dl_err *err)
{
    const dls_config *c = h->cfg;
    if (c->token_file != NULL &&
        read_secret(c->token_file, &h->token, &h->token_len, err) != DL_OK)
        return DL_EINPUT;
    if (c->tls_cert != NULL) {
        if (MHD_is_feature_supported(MHD_FEATURE_TLS) != MHD_YES)
            return dl_err_set(err, DL_EINPUT, "this libmicrohttpd has no "
                              "TLS support");
        if (read_secret(c->tls_cert, &h->tls_cert, NULL, err) != DL_OK ||
            read_secret(c->tls_key, &h->tls_key, NULL, err) != DL_OK)
            return DL_EINPUT;
    }
    return DL_OK;
}

int dls_http_start(const dls_config *cfg, dls_jobs *jobs, dls_pool *pool,
                   dls_waits *waits, dls_metrics *metrics, dls_http **out,
                   dl_err *err)
{
    *out = NULL;
    dls_http *h = calloc(1, sizeof *h);
    if (h == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    h->cfg = cfg;
    h->jobs = jobs;
    h->pool = pool;
    h->waits = waits;
    h->metrics = metrics;
    atomic_init(&h->draining, 0);
    atomic_init(&h->parked, 0);
    pthread_mutex_init(&h->mu, NULL);
    if (load_files(h, err) != DL_OK || (h->d = start_daemon(h, err)) ==
        NULL) {
        dls_http_free(h);
        return err && err->code ? err->code : DL_EIO;
    }
    const union MHD_DaemonInfo *info =
        MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_BIND_PORT);
    h->port = info ? info->port : cfg->listen_port;
    *out = h;
    return DL_OK;
}

int dls_http_port(const dls_http *h)
{
    return h->port;
}

void dls_http_drain(dls_http *h)
{
    atomic_store(&h->draining, 1);
    MHD_socket s = MHD_quiesce_daemon(h->d);
    if (s != MHD_INVALID_SOCKET)
        close(s);
}

void dls_http_wait_idle(dls_http *h, double seconds)
{
    double until = mono() + seconds;
    while (atomic_load(&h->parked) > 0 && mono() < until) {
        struct timespec ts = { 0, 10 * 1000 * 1000 };
        nanosleep(&ts, NULL);
    }
}

void dls_http_free(dls_http *h)
{
    if (h == NULL)
        return;
    if (h->d != NULL)
        MHD_stop_daemon(h->d);
    if (h->token != NULL)
        memset(h->token, 0, h->token_len);
    free(h->token);
    free(h->tls_cert);
    free(h->tls_key);
    pthread_mutex_destroy(&h->mu);
    free(h);
}
