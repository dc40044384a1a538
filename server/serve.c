/* serve.c: flags, start-up and shutdown of the service. See serve.h.
 * DESIGN: the only process-wide state is the signal mask: SIGTERM and
 * SIGINT are blocked before any thread starts (so every thread inherits
 * the mask) and the main thread collects them with sigwait(), which
 * needs neither a handler nor a global flag. Start order: spool (recovers
 * the jobs), metrics, wait registry, pool (starts the recovered queue),
 * HTTP; shutdown runs it backwards after the drain. */
#include "serve.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "config.h"
#include "embed.h"
#include "http.h"
#include "jobs.h"
#include "metrics.h"
#include "pool.h"
#include "waits.h"

typedef struct service {
    dls_config cfg;
    char self[PATH_MAX];
    int self_fd;           /* open executable for the workers, or -1 */
    dls_jobs *jobs;
    dls_metrics *metrics;
    dls_waits *waits;
    dls_pool *pool;
    dls_http *http;
} service;

static void job_done(void *ctx, const char *id, int state)
{
    (void)state;
    dls_waits_fire(ctx, id);
}

static int worker_bin(service *s, dl_err *err)
{
    if (s->cfg.worker_bin != NULL) {
        if (access(s->cfg.worker_bin, X_OK) != 0)
            return dl_err_set(err, DL_EINPUT, "--worker-bin %s: %s",
                              s->cfg.worker_bin, strerror(errno));
        snprintf(s->self, sizeof s->self, "%s", s->cfg.worker_bin);
        return DL_OK;
    }
    ssize_t n = readlink("/proc/self/exe", s->self, sizeof s->self - 1);
    if (n <= 0)
        return dl_err_set(err, DL_EIO, "cannot find my own executable "
                          "(/proc/self/exe): %s", strerror(errno));
    s->self[n] = '\0';
    /* Workers run this very file, even if a rebuild replaces the one at
     * the path: the daemon and its workers always agree. */
    s->self_fd = open("/proc/self/exe", O_RDONLY | O_CLOEXEC);
    return DL_OK;
}

static int start(service *s, dl_err *err)
{
    int rc = worker_bin(s, err);
    if (rc == DL_OK)
        rc = dls_jobs_open(s->cfg.spool, s->cfg.queue, &s->jobs, err);
    int nr;
    const char *const *names = dls_http_route_names(&nr);
    if (rc == DL_OK)
        rc = dls_metrics_new(nr, names, &s->metrics, err);
    if (rc == DL_OK)
        rc = dls_waits_new(&s->waits, err);
    if (rc != DL_OK)
        return rc;
    dls_jobs_set_listener(s->jobs, job_done, s->waits);
    dls_pool_config pc = {
        s->self, s->self_fd, s->cfg.workers, s->cfg.threads_per_job, s->cfg.helpers,
        s->cfg.job_time_limit, s->cfg.job_memory_limit,
        s->cfg.job_time_limit > 0 && s->cfg.job_time_limit < 120
            ? 120 : s->cfg.job_time_limit,
        s->cfg.retention,
    };
    if (pc.helper_time_limit <= 0)
        pc.helper_time_limit = 600;
    rc = dls_pool_new(&pc, s->jobs, s->metrics, &s->pool, err);
    if (rc == DL_OK)
        rc = dls_http_start(&s->cfg, s->jobs, s->pool, s->waits,
                            s->metrics, &s->http, err);
    return rc;
}

static void stop(service *s, int drain)
{
    if (drain && s->http != NULL) {
        dls_http_drain(s->http);
        dls_pool_drain(s->pool, s->cfg.grace);
    }
    if (s->waits != NULL)
        dls_waits_shutdown(s->waits);
    if (s->pool != NULL)
        dls_pool_stop(s->pool);
    if (s->http != NULL)
        dls_http_wait_idle(s->http, 5);
    dls_http_free(s->http);
    dls_pool_free(s->pool);
    dls_waits_free(s->waits);
    dls_metrics_free(s->metrics);
    dls_jobs_free(s->jobs);
    if (s->self_fd >= 0)
        close(s->self_fd);
}

int dls_serve_main(int argc, char **argv)
{
    service s;
    memset(&s, 0, sizeof s);
    s.self_fd = -1;
    dl_err err = { 0 };
    dls_config_default(&s.cfg);
    int rc = dls_config_parse(&s.cfg, argc, argv, &err);
    if (rc == 1) {
        fputs(dls_config_usage(), stdout);
        return 0;
    }
    if (rc != DL_OK) {
        fprintf(stderr, "desliver serve: %s\n%s", err.msg,
                dls_config_usage());
        return 2;
    }
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    pthread_sigmask(SIG_BLOCK, &set, NULL);
    signal(SIGPIPE, SIG_IGN);
    if (start(&s, &err) != DL_OK) {
        fprintf(stderr, "desliver serve: %s\n", err.msg);
        stop(&s, 0);
        return 1;
    }
    int v6 = strchr(s.cfg.listen_host, ':') != NULL;
    printf("listening on %s%s%s:%d\n", v6 ? "[" : "", s.cfg.listen_host,
           v6 ? "]" : "", dls_http_port(s.http));
    fflush(stdout);
    const char *doc = s.cfg.openapi;
    if (doc == NULL && dls_openapi_embedded == NULL)
        doc = "api/openapi.yaml";
    if (doc != NULL && access(doc, R_OK) != 0)
        fprintf(stderr, "desliver serve: warning: %s not found; "
                "/v1/openapi.yaml will answer 404 (see --openapi)\n", doc);
    int sig = 0;
    while (sigwait(&set, &sig) != 0)
        ;
    fprintf(stderr, "desliver serve: %s: draining (up to %g s for running "
            "jobs)\n", sig == SIGINT ? "SIGINT" : "SIGTERM", s.cfg.grace);
    stop(&s, 1);
    fprintf(stderr, "desliver serve: stopped\n");
    return 0;
}
