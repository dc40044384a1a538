/* problem.c: see problem.h. */
#include "problem.h"

#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const struct {
    int status;
    const char *slug, *title;
} kinds[DLS_P_N] = {
    [DLS_P_MALFORMED_JSON] = { 400, "malformed-json",
                               "The body is not well-formed JSON" },
    [DLS_P_BAD_REQUEST] = { 400, "bad-request", "Bad request" },
    [DLS_P_UNAUTHORIZED] = { 401, "unauthorized",
                             "Missing or wrong bearer token" },
    [DLS_P_NOT_FOUND] = { 404, "not-found", "Not found" },
    [DLS_P_METHOD] = { 405, "method-not-allowed", "Method not allowed" },
    [DLS_P_NOT_READY] = { 409, "no-result", "The job has no result" },
    [DLS_P_TOO_LARGE] = { 413, "body-too-large",
                          "The request body is too large" },
    [DLS_P_MEDIA_TYPE] = { 415, "unsupported-media-type",
                           "The body must be application/json" },
    [DLS_P_INVALID_INPUT] = { 422, "invalid-input",
                              "The input is invalid" },
    [DLS_P_INTERNAL] = { 500, "internal", "Internal server error" },
    [DLS_P_WORKER_CRASHED] = { 500, "worker-crashed",
                               "The job's worker process crashed" },
    [DLS_P_TIME_LIMIT] = { 500, "time-limit",
                           "The job ran past its time limit" },
    [DLS_P_MEMORY_LIMIT] = { 500, "memory-limit",
                             "The job exceeded its memory limit" },
    [DLS_P_JOB_FAILED] = { 500, "job-failed", "The job failed" },
    [DLS_P_NOT_IMPLEMENTED] = { 501, "not-implemented",
                                "Not implemented" },
    [DLS_P_QUEUE_FULL] = { 503, "queue-full", "The job queue is full" },
    [DLS_P_SHUTTING_DOWN] = { 503, "shutting-down",
                              "The service is shutting down" },
};

static int valid_kind(int kind)
{
    return kind >= 0 && kind < DLS_P_N;
}

int dls_problem_status(int kind)
{
    return valid_kind(kind) ? kinds[kind].status : 500;
}

const char *dls_problem_slug(int kind)
{
    return valid_kind(kind) ? kinds[kind].slug : "internal";
}

const char *dls_problem_title(int kind)
{
    return valid_kind(kind) ? kinds[kind].title : "Internal server error";
}

int dls_problem_kind(const char *slug)
{
    for (int k = 0; k < DLS_P_N; k++)
        if (strcmp(kinds[k].slug, slug) == 0)
            return k;
    return -1;
}

void dls_problem_set(dls_problem *p, int kind, const char *fmt, ...)
{
    p->kind = kind;
    p->status = 0;
    p->instance = NULL;
    p->offset = -1;
    p->path[0] = '\0';
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->detail, sizeof p->detail, fmt, ap);
    va_end(ap);
}

void dls_problem_json(dls_buf *b, const dls_problem *p)
{
    int status = p->status ? p->status : dls_problem_status(p->kind);
    dls_buf_printf(b, "{\"type\": \"urn:desliver:problem:%s\", \"title\": ",
                   dls_problem_slug(p->kind));
    dls_buf_json_str(b, dls_problem_title(p->kind));
    dls_buf_printf(b, ", \"status\": %d, \"detail\": ", status);
    dls_buf_json_str(b, p->detail);
    if (p->instance != NULL) {
        dls_buf_puts(b, ", \"instance\": ");
        dls_buf_json_str(b, p->instance);
    }
    if (p->offset >= 0)
        dls_buf_printf(b, ", \"offset\": %lld", p->offset);
    if (p->path[0] != '\0') {
        dls_buf_puts(b, ", \"path\": ");
        dls_buf_json_str(b, p->path);
    }
    dls_buf_puts(b, "}");
}

/* "byte N" anywhere in s gives N. */
static long long find_offset(const char *s)
{
    for (const char *q = strstr(s, "byte "); q; q = strstr(q + 1, "byte ")) {
        if (isdigit((unsigned char)q[5]))
            return strtoll(q + 5, NULL, 10);
    }
    return -1;
}

/* A leading JSON path: letters, digits, '_', '.', and [index] groups; kept
 * only if it looks like one (has '[' or '.', or is followed by ':' or
 * " = "), so that plain prose ("fewer than 4 points") is not taken. */
static void find_path(const char *s, char *out, size_t size)
{
    out[0] = '\0';
    size_t n = 0;
    int structured = 0;
    if (!isalpha((unsigned char)s[0]) && s[0] != '_')
        return;
    while (isalnum((unsigned char)s[n]) || s[n] == '_' || s[n] == '.' ||
           s[n] == '[' || s[n] == ']') {
        if (s[n] == '[' || s[n] == '.')
            structured = 1;
        n++;
    }
    if (n == 0 || n >= size)
        return;
    if (!structured && s[n] != ':' && strncmp(s + n, " = ", 3) != 0)
        return;
    memcpy(out, s, n);
    out[n] = '\0';
}

static int leading_status(const char *s)
{
    if (isdigit((unsigned char)s[0]) && isdigit((unsigned char)s[1]) &&
        isdigit((unsigned char)s[2]) && s[3] == ':' && s[4] == ' ') {
        int v = atoi(s);
        if (v >= 400 && v <= 599)
            return v;
    }
    return 0;
}

void dls_problem_from_cli(const char *line, const char *file, int *status,
                          dls_problem *p)
{
    const char *s = line;
    if (strncmp(s, "desliver: ", 10) == 0)
        s += 10;
    size_t fl = file ? strlen(file) : 0;
    if (fl > 0 && strncmp(s, file, fl) == 0 && strncmp(s + fl, ": ", 2) == 0)
        s += fl + 2;
    /* Another file name (the worker's output path): never shown, it only
     * tells spool internals. A JSON path has no '/'. */
    size_t word = strcspn(s, " :");
    if (s[word] == ':' && s[word + 1] == ' ' && memchr(s, '/', word))
        s += word + 2;
    *status = leading_status(s);
    if (*status == 0) {
        /* "desliver: SOMEFILE: 422: ..." with a file we did not name. */
        const char *c = strstr(s, ": ");
        if (c != NULL && (*status = leading_status(c + 2)) != 0)
            s = c + 2;
    }
    if (*status != 0)
        s += 5;
    snprintf(p->detail, sizeof p->detail, "%s", s);
    size_t n = strlen(p->detail);
    while (n > 0 && (p->detail[n - 1] == '\n' || p->detail[n - 1] == '\r'))
        p->detail[--n] = '\0';
    p->offset = find_offset(p->detail);
    find_path(p->detail, p->path, sizeof p->path);
}

int dls_cli_status_guess(const char *detail)
{
    static const char *const internal[] = {
        "out of memory", "internal error", "input/output error",
        "cannot open", "cannot read", "cannot write", "No such file",
        "Permission denied", "No space left", "read failed",
        "write failed",
    };
    if (strncmp(detail, "malformed JSON", 14) == 0)
        return 400;
    for (size_t i = 0; i < sizeof internal / sizeof internal[0]; i++)
        if (strstr(detail, internal[i]) != NULL)
            return 500;
    return 422;
}

static void copy_line(const char *s, size_t n, char *out, size_t size)
{
    if (n >= size)
        n = size - 1;
    memcpy(out, s, n);
    out[n] = '\0';
}

void dls_cli_first_error(const char *text, char *out, size_t size)
{
    const char *first = NULL;
    size_t first_n = 0;
    for (const char *s = text; *s;) {
        const char *e = strchr(s, '\n');
        size_t n = e ? (size_t)(e - s) : strlen(s);
        if (strncmp(s, "desliver: ", 10) == 0) {
            copy_line(s, n, out, size);
            return;
        }
        if (first == NULL && n > 0) {
            first = s;
            first_n = n;
        }
        s += n + (e != NULL);
    }
    copy_line(first ? first : "", first_n, out, size);
}

void dls_cli_last_error(const char *text, char *out, size_t size)
{
    const char *last = NULL, *last_any = NULL;
    size_t last_n = 0, last_any_n = 0;
    for (const char *s = text; *s;) {
        const char *e = strchr(s, '\n');
        size_t n = e ? (size_t)(e - s) : strlen(s);
        if (strncmp(s, "desliver: ", 10) == 0) {
            last = s;
            last_n = n;
        }
        if (n > 0) {
            last_any = s;
            last_any_n = n;
        }
        s += n + (e != NULL);
    }
    if (last != NULL)
        copy_line(last, last_n, out, size);
    else
        copy_line(last_any ? last_any : "", last_any_n, out, size);
}
