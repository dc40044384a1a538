/* problem.h: error responses in the form of RFC 9457 (problem details,
 * application/problem+json), and the reading of the one-line error messages
 * that desliver's own subcommands print, so that a worker's or validator's
 * refusal reaches the client with its place (byte offset or JSON path). */
#ifndef DLS_PROBLEM_H
#define DLS_PROBLEM_H

#include <stddef.h>

#include "buf.h"

/* Problem kinds: each has a fixed status, type URI and title. */
enum {
    DLS_P_MALFORMED_JSON,   /* 400 */
    DLS_P_BAD_REQUEST,      /* 400 */
    DLS_P_UNAUTHORIZED,     /* 401 */
    DLS_P_NOT_FOUND,        /* 404 */
    DLS_P_METHOD,           /* 405 */
    DLS_P_NOT_READY,        /* 409: the job has no result (yet) */
    DLS_P_TOO_LARGE,        /* 413 */
    DLS_P_MEDIA_TYPE,       /* 415 */
    DLS_P_INVALID_INPUT,    /* 422 */
    DLS_P_INTERNAL,         /* 500 */
    DLS_P_WORKER_CRASHED,   /* 500: a job's worker died of a signal */
    DLS_P_TIME_LIMIT,       /* 500: a job ran past --job-time-limit */
    DLS_P_MEMORY_LIMIT,     /* 500: a job hit --job-memory-limit */
    DLS_P_JOB_FAILED,       /* 500: the worker refused or failed the job */
    DLS_P_NOT_IMPLEMENTED,  /* 501 */
    DLS_P_QUEUE_FULL,       /* 503 */
    DLS_P_SHUTTING_DOWN,    /* 503 */
    DLS_P_N
};

typedef struct dls_problem {
    int kind;            /* DLS_P_* */
    int status;          /* 0: the kind's status; else overrides it */
    char detail[512];    /* what was wrong, and where */
    const char *instance;/* request path or job URL; may be NULL */
    long long offset;    /* >= 0: byte offset of a syntax error, else -1 */
    char path[128];      /* JSON path of the bad value, "" if unknown */
} dls_problem;

/* Sets kind, default status, offset -1, empty path, and detail from a
 * printf format. [fails: none] */
void dls_problem_set(dls_problem *p, int kind, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Status, short name ("malformed-json") and title of a kind.
 * [fails: none] */
int dls_problem_status(int kind);
const char *dls_problem_slug(int kind);
const char *dls_problem_title(int kind);

/* Kind of a slug, or -1. [fails: none] */
int dls_problem_kind(const char *slug);

/* Appends p as a JSON object: type ("urn:desliver:problem:SLUG"), title,
 * status, detail, instance, and offset / path when known. [fails: oom] */
void dls_problem_json(dls_buf *b, const dls_problem *p);

/* Reads one error line of a desliver subcommand, of the form
 *   "desliver: [FILE: ][STATUS: ]DETAIL"
 * (STATUS three digits, 400..599; FILE stripped only when it equals file,
 * which may be NULL). Sets *status (0 when absent) and fills p's detail,
 * offset ("byte N" in the text) and path (a leading JSON path such as
 * "points[17][2]" or "options.seed"). [fails: none] */
void dls_problem_from_cli(const char *line, const char *file, int *status,
                          dls_problem *p);

/* The HTTP status a desliver error message (exit status 1, no explicit
 * STATUS) stands for: 400 for JSON syntax ("malformed JSON ..."), 500 for
 * the program's own trouble (memory, files, internal errors), 422 for
 * everything else (shape, numbers, options, geometry). [fails: none] */
int dls_cli_status_guess(const char *detail);

/* The first line of text starting with "desliver: ", else its first
 * non-empty line, copied into out (truncated). [fails: none] */
void dls_cli_first_error(const char *text, char *out, size_t size);

/* The same, searching from the end (the last error a worker printed). */
void dls_cli_last_error(const char *text, char *out, size_t size);

#endif
