/* proc.h: child processes of the daemon (job workers, validators,
 * exporters): spawning with a fixed descriptor layout and resource
 * limits, and turning their exits and progress lines into words.
 * DESIGN: the daemon is multithreaded, so between fork() and exec() the
 * child only makes async-signal-safe system calls; everything (argv,
 * descriptors) is prepared before the fork. */
#ifndef DLS_PROC_H
#define DLS_PROC_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "err.h"

typedef struct dls_spawn {
    const char *const *argv; /* argv[0]: the program path; NULL-ended */
    int fd_out;          /* becomes the child's 1 (-1: /dev/null) */
    int fd_err;          /* becomes 2 (-1: /dev/null) */
    int fd_3;            /* becomes 3 (-1: none) */
    uint64_t mem_limit;  /* RLIMIT_AS in bytes, 0: none */
    int exec_fd;         /* >= 0: run this open file (execveat), argv[0]
                            only names it; -1: run the file at argv[0] */
} dls_spawn;

/* Forks and execs; stdin is /dev/null, every other descriptor is closed,
 * signal mask and dispositions are reset. *pidfd gets a pollable process
 * descriptor, or -1 where the kernel has none. When a step in the child
 * fails it prints "desliver serve: cannot start the child: STEP failed,
 * errno N" on its stderr and exits 127. [fails: io] */
int dls_proc_spawn(const dls_spawn *s, pid_t *pid, int *pidfd, dl_err *err);

/* "SIGSEGV" for 11, "signal 99" for an unknown one (into buf).
 * [fails: none] */
const char *dls_signal_name(int sig, char *buf, size_t size);

/* One progress line of a worker, "progress PHASE FRACTION" (the newline
 * stripped). 1 when it parses, 0 otherwise. [fails: none] */
int dls_parse_progress(const char *line, char *phase, size_t size,
                       double *fraction);

/* Why a job's worker ended, as the pool reports it. */
enum { DLS_END_OK, DLS_END_EXIT, DLS_END_SIGNAL, DLS_END_TIME,
       DLS_END_MEMORY };

typedef struct dls_exit {
    int wstatus;           /* from waitpid */
    int killed_for_time;   /* 1: the supervisor killed it at the deadline */
    double time_limit;     /* seconds */
    uint64_t mem_limit;    /* bytes, 0: none */
    long maxrss_kb;        /* peak resident size from wait4 */
    const char *last_line; /* last error line of its stderr, may be "" */
} dls_exit;

/* Classifies an exit and writes a sentence for the job's error, e.g.
 * "worker killed by signal 11 (SIGSEGV)", "time limit of 30 s exceeded",
 * "memory limit of 1073741824 bytes exceeded (...)". [fails: none] */
int dls_describe_exit(const dls_exit *e, char *detail, size_t size);

#endif
