/* progress.c: progress of long runs. On a terminal (and not --quiet) the
 * phase and percentage are redrawn on one stderr line, at most 10 times a
 * second and only once the run has lasted a second; with --progress-fd the
 * lines "progress PHASE FRACTION\n" go to that descriptor (the server's
 * workers report through it), at most 20 a second plus every phase
 * change. */
#include "cli.h"

#include <string.h>
#include <time.h>
#include <unistd.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void cli_progress_init(cli_progress *p, int quiet, int fd)
{
    memset(p, 0, sizeof *p);
    p->tty = !quiet && isatty(STDERR_FILENO);
    p->fd = fd;
    p->start = now();
    p->last = p->last_tty = -1.0;
}

/* Writes all of s to fd; errors are ignored (a reader that went away must
 * not stop the run). */
static void put_fd(int fd, const char *s, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, s, n);
        if (w <= 0)
            return;
        s += w;
        n -= (size_t)w;
    }
}

int cli_progress_cb(void *ctx, const char *phase, double fraction)
{
    cli_progress *p = ctx;
    double t = now();
    int changed = p->last_phase == NULL || strcmp(p->last_phase, phase) != 0;
    p->last_phase = phase;
    if (!(fraction >= 0))
        fraction = 0;
    if (fraction > 1)
        fraction = 1;
    if (p->fd >= 0 && (changed || fraction >= 1 || t - p->last >= 0.05)) {
        char line[96];
        int n = snprintf(line, sizeof line, "progress %s %.4f\n", phase,
                         fraction);
        if (n > 0 && (size_t)n < sizeof line)
            put_fd(p->fd, line, (size_t)n);
        p->last = t;
    }
    if (p->tty && t - p->start >= 1.0
        && (changed || t - p->last_tty >= 0.1)) {
        fprintf(stderr, "\r%-10s %5.1f%%   ", phase, 100.0 * fraction);
        fflush(stderr);
        p->shown = 1;
        p->last_tty = t;
    }
    return 0;
}

void cli_progress_done(cli_progress *p)
{
    if (p->shown)
        fputs("\r                    \r", stderr);
    p->shown = 0;
}
