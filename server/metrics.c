/* metrics.c: see metrics.h. Request counters live in a small array of
 * (route, method, status) triples searched linearly: the distinct triples
 * a service sees number in the tens. */
#include "metrics.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

static const char *const methods[] = {
    "GET", "HEAD", "POST", "PUT", "DELETE", "PATCH", "OPTIONS", "other"
};
#define N_METHODS (int)(sizeof methods / sizeof methods[0])

static const double buckets[] = {
    0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 300, 1800
};
#define N_BUCKETS (int)(sizeof buckets / sizeof buckets[0])

typedef struct counter {
    int route, method, status;
    int64_t n;
} counter;

struct dls_metrics {
    pthread_mutex_t mu;
    int n_routes;
    const char *const *routes;
    counter *req;
    int n_req, cap_req;
    int64_t dur_bucket[N_BUCKETS + 1]; /* last: +Inf */
    double dur_sum;
    int64_t dur_count;
    int64_t finished[DLS_N_STATES];
    int64_t submitted, restarts;
};

int dls_metrics_new(int n_routes, const char *const *routes,
                    dls_metrics **out, dl_err *err)
{
    dls_metrics *m = calloc(1, sizeof *m);
    *out = m;
    if (m == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    pthread_mutex_init(&m->mu, NULL);
    m->n_routes = n_routes;
    m->routes = routes;
    return DL_OK;
}

void dls_metrics_free(dls_metrics *m)
{
    if (m == NULL)
        return;
    pthread_mutex_destroy(&m->mu);
    free(m->req);
    free(m);
}

static int method_index(const char *method)
{
    for (int i = 0; i < N_METHODS - 1; i++)
        if (strcmp(method, methods[i]) == 0)
            return i;
    return N_METHODS - 1;
}

void dls_metrics_request(dls_metrics *m, int route, const char *method,
                         int status)
{
    if (route < 0 || route > m->n_routes)
        route = m->n_routes;
    int mi = method_index(method);
    pthread_mutex_lock(&m->mu);
    int i = 0;
    while (i < m->n_req && !(m->req[i].route == route &&
                             m->req[i].method == mi &&
                             m->req[i].status == status))
        i++;
    if (i == m->n_req && m->n_req == m->cap_req) {
        int cap = m->cap_req ? 2 * m->cap_req : 32;
        counter *c = realloc(m->req, (size_t)cap * sizeof *c);
        if (c != NULL) {
            m->req = c;
            m->cap_req = cap;
        }
    }
    if (i < m->cap_req) {
        if (i == m->n_req) {
            m->req[i] = (counter){ route, mi, status, 0 };
            m->n_req++;
        }
        m->req[i].n++;
    }
    pthread_mutex_unlock(&m->mu);
}

void dls_metrics_job(dls_metrics *m, int state, double seconds)
{
    pthread_mutex_lock(&m->mu);
    if (state >= 0 && state < DLS_N_STATES)
        m->finished[state]++;
    int b = 0;
    while (b < N_BUCKETS && seconds > buckets[b])
        b++;
    m->dur_bucket[b]++;
    m->dur_sum += seconds;
    m->dur_count++;
    pthread_mutex_unlock(&m->mu);
}

void dls_metrics_submitted(dls_metrics *m)
{
    pthread_mutex_lock(&m->mu);
    m->submitted++;
    pthread_mutex_unlock(&m->mu);
}

void dls_metrics_worker_restart(dls_metrics *m)
{
    pthread_mutex_lock(&m->mu);
    m->restarts++;
    pthread_mutex_unlock(&m->mu);
}

static void gauge(dls_buf *b, const char *name, const char *help, int64_t v)
{
    dls_buf_printf(b, "# HELP %s %s\n# TYPE %s gauge\n%s %lld\n", name, help,
                   name, name, (long long)v);
}

static void render_gauges(const dls_gauges *g, dls_buf *b)
{
    dls_buf_puts(b, "# HELP desliver_jobs Jobs in the store by state.\n"
                    "# TYPE desliver_jobs gauge\n");
    for (int s = 0; s < DLS_N_STATES; s++)
        dls_buf_printf(b, "desliver_jobs{state=\"%s\"} %lld\n",
                       dls_state_name(s), (long long)g->jobs[s]);
    gauge(b, "desliver_queue_depth", "Jobs waiting for a worker.",
          g->jobs[DLS_QUEUED]);
    gauge(b, "desliver_queue_capacity", "Queued jobs accepted at most.",
          g->queue_capacity);
    gauge(b, "desliver_workers", "Jobs that may run at once.", g->workers);
    gauge(b, "desliver_workers_busy", "Worker processes running jobs.",
          g->running);
    gauge(b, "desliver_helpers_busy",
          "Validation and export processes running.", g->helpers);
    gauge(b, "desliver_requests_waiting",
          "Requests parked by ?wait until their job finishes.", g->waiting);
}

static void render_counters(dls_metrics *m, dls_buf *b)
{
    dls_buf_puts(b, "# HELP desliver_http_requests_total HTTP requests "
                    "answered, by route, method and status.\n"
                    "# TYPE desliver_http_requests_total counter\n");
    for (int i = 0; i < m->n_req; i++) {
        const counter *c = &m->req[i];
        const char *r = c->route < m->n_routes ? m->routes[c->route]
                                               : "unmatched";
        dls_buf_printf(b, "desliver_http_requests_total{route=\"%s\","
                       "method=\"%s\",code=\"%d\"} %lld\n", r,
                       methods[c->method], c->status, (long long)c->n);
    }
    dls_buf_printf(b, "# HELP desliver_jobs_submitted_total Jobs accepted."
                   "\n# TYPE desliver_jobs_submitted_total counter\n"
                   "desliver_jobs_submitted_total %lld\n",
                   (long long)m->submitted);
    dls_buf_puts(b, "# HELP desliver_jobs_finished_total Jobs that reached"
                    " a final state.\n"
                    "# TYPE desliver_jobs_finished_total counter\n");
    for (int s = DLS_SUCCEEDED; s < DLS_N_STATES; s++)
        dls_buf_printf(b, "desliver_jobs_finished_total{state=\"%s\"} "
                       "%lld\n", dls_state_name(s),
                       (long long)m->finished[s]);
    dls_buf_printf(b, "# HELP desliver_worker_restarts_total Workers that "
                   "died of a signal or were killed at a limit.\n"
                   "# TYPE desliver_worker_restarts_total counter\n"
                   "desliver_worker_restarts_total %lld\n",
                   (long long)m->restarts);
}

static void render_histogram(dls_metrics *m, dls_buf *b)
{
    dls_buf_puts(b, "# HELP desliver_job_duration_seconds Wall-clock time "
                    "of finished jobs, from start to end.\n"
                    "# TYPE desliver_job_duration_seconds histogram\n");
    int64_t cum = 0;
    for (int i = 0; i <= N_BUCKETS; i++) {
        cum += m->dur_bucket[i];
        if (i < N_BUCKETS)
            dls_buf_printf(b, "desliver_job_duration_seconds_bucket"
                           "{le=\"%g\"} %lld\n", buckets[i], (long long)cum);
        else
            dls_buf_printf(b, "desliver_job_duration_seconds_bucket"
                           "{le=\"+Inf\"} %lld\n", (long long)cum);
    }
    dls_buf_printf(b, "desliver_job_duration_seconds_sum %.6f\n"
                   "desliver_job_duration_seconds_count %lld\n", m->dur_sum,
                   (long long)m->dur_count);
}

void dls_metrics_render(dls_metrics *m, const dls_gauges *g, dls_buf *out)
{
    render_gauges(g, out);
    pthread_mutex_lock(&m->mu);
    render_counters(m, out);
    render_histogram(m, out);
    pthread_mutex_unlock(&m->mu);
}
