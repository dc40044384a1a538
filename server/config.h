/* config.h: the flags of `desliver serve`, parsed into a plain struct.
 * Parsing is pure (no I/O beyond what the caller prints), so it is unit
 * tested; defaults are documented in dls_config_usage(). */
#ifndef DLS_CONFIG_H
#define DLS_CONFIG_H

#include <stdint.h>

#include "err.h"

typedef struct dls_config {
    char listen_host[64];     /* numeric IPv4 or IPv6 address */
    int listen_port;          /* 0: pick a free port */
    int workers;              /* jobs running at once */
    int threads_per_job;      /* --threads passed to each worker */
    const char *spool;        /* spool directory */
    uint64_t max_body;        /* bytes accepted in a request body */
    int queue;                /* queued (not running) jobs accepted */
    double job_time_limit;    /* seconds of wall clock per job, 0: none */
    uint64_t job_memory_limit;/* RLIMIT_AS of a worker in bytes, 0: none */
    const char *token_file;   /* bearer token file, NULL: no auth */
    double retention;         /* seconds a finished job is kept */
    const char *tls_cert;     /* PEM files, both or neither */
    const char *tls_key;
    double grace;             /* seconds running jobs get on SIGTERM */
    const char *openapi;      /* served at /v1/openapi.yaml; NULL: the
                                 embedded copy, else api/openapi.yaml */
    const char *source_url;   /* where the source is (AGPL) */
    const char *source_file;  /* a source archive served at /v1/source */
    const char *worker_bin;   /* desliver binary for workers, NULL: self */
    int http_threads;         /* libmicrohttpd thread pool size */
    int max_connections;      /* connection limit */
    int idle_timeout;         /* seconds before an idle connection closes */
    int max_wait;             /* cap of ?wait=S in seconds */
    int helpers;              /* validate/export children at once */
    int verbose;              /* 1: one log line per request on stderr */
} dls_config;

/* Defaults (the machine's core count decides workers and threads).
 * [fails: none] */
void dls_config_default(dls_config *c);

/* Parses argv[1..argc-1] (argv[0] is "serve"); strings point into argv.
 * Returns DL_OK, DL_EINPUT with a message naming the flag, or 1 when
 * --help was given. [fails: input] */
int dls_config_parse(dls_config *c, int argc, char **argv, dl_err *err);

/* The usage text. [fails: none] */
const char *dls_config_usage(void);

/* "123", "64K", "256M", "2G" (powers of 1024) to bytes. [fails: input] */
int dls_parse_size(const char *s, uint64_t *out);

/* "ADDR:PORT", "[V6ADDR]:PORT" or ":PORT". [fails: input] */
int dls_parse_listen(const char *s, char *host, int hostsize, int *port);

#endif
