/* config.c: see config.h. */
#include "config.h"

#include <errno.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int ncores(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (n > 256 ? 256 : (int)n);
}

void dls_config_default(dls_config *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->listen_host, sizeof c->listen_host, "127.0.0.1");
    c->listen_port = 8080;
    c->workers = ncores();
    c->spool = "spool";
    c->max_body = (uint64_t)256 << 20;
    c->queue = 1024;
    c->job_time_limit = 600;
    c->retention = 86400;
    c->grace = 30;
    c->source_url = "https://www.gnu.org/licenses/agpl-3.0.html";
    c->http_threads = ncores() < 2 ? 2 : ncores();
    c->max_connections = 512;
    c->idle_timeout = 30;
    c->max_wait = 600;
}

const char *dls_config_usage(void)
{
    return
"usage: desliver serve [options]\n"
"  --listen ADDR:PORT     address to listen on (127.0.0.1:8080; port 0\n"
"                         picks a free port, printed on stdout)\n"
"  --workers N            jobs running at once (number of cores)\n"
"  --threads N            threads per job (cores / workers)\n"
"  --spool DIR            job store (./spool)\n"
"  --max-body BYTES       largest request body, K/M/G suffixes (256M)\n"
"  --queue N              queued jobs accepted before 503 (1024)\n"
"  --job-time-limit S     wall-clock seconds per job, 0 = none (600)\n"
"  --job-memory-limit B   address-space limit per worker, 0 = none (0)\n"
"  --token-file F         require 'Authorization: Bearer TOKEN' on /v1/\n"
"  --retention S          seconds finished jobs are kept (86400)\n"
"  --tls-cert F --tls-key F   serve HTTPS (PEM files)\n"
"  --grace S              on SIGTERM, seconds running jobs may finish (30)\n"
"  --openapi FILE         served at /v1/openapi.yaml (the copy built in,\n"
"                         else api/openapi.yaml)\n"
"  --source-url URL       where users get the source (AGPL-3.0)\n"
"  --source-file F        source archive served at /v1/source\n"
"  --worker-bin PATH      desliver binary run by workers (this one)\n"
"  --http-threads N       HTTP thread pool (max(2, cores))\n"
"  --max-connections N    open connections at most (512)\n"
"  --idle-timeout S       idle connections are closed after S s (30)\n"
"  --max-wait S           cap of ?wait=S (600)\n"
"  --verbose              log every request on stderr\n";
}

int dls_parse_size(const char *s, uint64_t *out)
{
    char *end;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (end == s || errno != 0 || s[0] == '-')
        return DL_EINPUT;
    int shift = 0;
    switch (*end) {
    case '\0': break;
    case 'k': case 'K': shift = 10; end++; break;
    case 'm': case 'M': shift = 20; end++; break;
    case 'g': case 'G': shift = 30; end++; break;
    default: return DL_EINPUT;
    }
    if (*end != '\0' || (shift && v > (~0ULL >> shift)))
        return DL_EINPUT;
    *out = (uint64_t)v << shift;
    return DL_OK;
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi)
        return DL_EINPUT;
    *out = (int)v;
    return DL_OK;
}

static int parse_seconds(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v) || v < 0 || v > 1e9)
        return DL_EINPUT;
    *out = v;
    return DL_OK;
}

int dls_parse_listen(const char *s, char *host, int hostsize, int *port)
{
    const char *colon, *h = s;
    size_t hl;
    if (s[0] == '[') {
        const char *close = strchr(s, ']');
        if (close == NULL || close[1] != ':')
            return DL_EINPUT;
        h = s + 1;
        hl = (size_t)(close - h);
        colon = close + 1;
    } else {
        colon = strrchr(s, ':');
        if (colon == NULL)
            return DL_EINPUT;
        hl = (size_t)(colon - s);
    }
    if (hl >= (size_t)hostsize)
        return DL_EINPUT;
    if (parse_int(colon + 1, 0, 65535, port) != DL_OK)
        return DL_EINPUT;
    if (hl == 0)
        snprintf(host, (size_t)hostsize, "%s", s[0] == '[' ? "::" :
                 "0.0.0.0");
    else
        snprintf(host, (size_t)hostsize, "%.*s", (int)hl, h);
    return DL_OK;
}

enum { T_INT, T_SIZE, T_SECONDS, T_STR, T_LISTEN };

typedef struct flag {
    const char *name;
    int type;
    size_t off;   /* offset of the field in dls_config */
    int lo, hi;   /* for T_INT */
} flag;

#define F(n, t, field, lo, hi) { n, t, offsetof(dls_config, field), lo, hi }
static const flag flags[] = {
    F("--listen", T_LISTEN, listen_host, 0, 0),
    F("--workers", T_INT, workers, 1, 1024),
    F("--threads", T_INT, threads_per_job, 1, 1024),
    F("--spool", T_STR, spool, 0, 0),
    F("--max-body", T_SIZE, max_body, 0, 0),
    F("--queue", T_INT, queue, 0, 1000000),
    F("--job-time-limit", T_SECONDS, job_time_limit, 0, 0),
    F("--job-memory-limit", T_SIZE, job_memory_limit, 0, 0),
    F("--token-file", T_STR, token_file, 0, 0),
    F("--retention", T_SECONDS, retention, 0, 0),
    F("--tls-cert", T_STR, tls_cert, 0, 0),
    F("--tls-key", T_STR, tls_key, 0, 0),
    F("--grace", T_SECONDS, grace, 0, 0),
    F("--openapi", T_STR, openapi, 0, 0),
    F("--source-url", T_STR, source_url, 0, 0),
    F("--source-file", T_STR, source_file, 0, 0),
    F("--worker-bin", T_STR, worker_bin, 0, 0),
    F("--http-threads", T_INT, http_threads, 1, 256),
    F("--max-connections", T_INT, max_connections, 4, 100000),
    F("--idle-timeout", T_INT, idle_timeout, 1, 86400),
    F("--max-wait", T_INT, max_wait, 0, 86400),
};
#undef F

static int apply(dls_config *c, const flag *f, const char *v, dl_err *err)
{
    char *base = (char *)c + f->off;
    int rc = DL_EINPUT;
    switch (f->type) {
    case T_INT: rc = parse_int(v, f->lo, f->hi, (int *)(void *)base); break;
    case T_SIZE: rc = dls_parse_size(v, (uint64_t *)(void *)base); break;
    case T_SECONDS: rc = parse_seconds(v, (double *)(void *)base); break;
    case T_STR:
        *(const char **)(void *)base = v;
        rc = v[0] ? DL_OK : DL_EINPUT;
        break;
    case T_LISTEN:
        rc = dls_parse_listen(v, c->listen_host, sizeof c->listen_host,
                              &c->listen_port);
        break;
    }
    if (rc != DL_OK)
        return dl_err_set(err, DL_EINPUT, "%s %s: invalid value", f->name,
                          v);
    return DL_OK;
}

int dls_config_parse(dls_config *c, int argc, char **argv, dl_err *err)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0)
            return 1;
        if (strcmp(a, "--verbose") == 0) {
            c->verbose = 1;
            continue;
        }
        const flag *f = NULL;
        for (size_t k = 0; k < sizeof flags / sizeof flags[0]; k++)
            if (strcmp(a, flags[k].name) == 0)
                f = &flags[k];
        if (f == NULL)
            return dl_err_set(err, DL_EINPUT, "%s: unknown option", a);
        if (i + 1 >= argc)
            return dl_err_set(err, DL_EINPUT, "%s: missing value", a);
        int rc = apply(c, f, argv[++i], err);
        if (rc != DL_OK)
            return rc;
    }
    if ((c->tls_cert == NULL) != (c->tls_key == NULL))
        return dl_err_set(err, DL_EINPUT,
                          "--tls-cert and --tls-key go together");
    if (c->threads_per_job == 0) {
        int t = ncores() / c->workers;
        c->threads_per_job = t < 1 ? 1 : t;
    }
    if (c->helpers == 0)
        c->helpers = c->workers < 2 ? 2 : c->workers;
    return DL_OK;
}
