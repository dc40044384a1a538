/* proc.c: see proc.h. */
#include "proc.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

/* In the child: moves fd to target. Sources were first lifted above 9 so
 * that no dup2 can clobber another source. */
static int lift(int fd)
{
    return fd < 0 ? -1 : fcntl(fd, F_DUPFD, 10);
}

/* In the child: says on its stderr which step failed and exits 127.
 * Only write(2): nothing else is async-signal-safe here. */
static void child_fail(const char *step)
{
    char msg[160], num[16];
    int e = errno, n = 0;
    do {
        num[n++] = (char)('0' + e % 10);
        e /= 10;
    } while (e > 0 && n < 15);
    size_t len = 0;
    const char *parts[] = { "desliver serve: cannot start the child: ", step,
                            " failed, errno " };
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++)
        for (const char *c = parts[i]; *c && len < sizeof msg - 20; c++)
            msg[len++] = *c;
    while (n > 0)
        msg[len++] = num[--n];
    msg[len++] = '\n';
    ssize_t w = write(2, msg, len);
    (void)w;
    _exit(127);
}

static void child(const dls_spawn *s, int devnull, pid_t parent)
{
    /* A worker must not outlive a daemon killed with -9: its restart runs
     * the job again. (The signal comes when the forking thread, the
     * supervisor, ends: the daemon kills its children then anyway.) */
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
        child_fail("prctl");
    int out = s->fd_out >= 0 ? lift(s->fd_out) : lift(devnull);
    int errfd = s->fd_err >= 0 ? lift(s->fd_err) : lift(devnull);
    int three = lift(s->fd_3);
    int exe = s->exec_fd >= 0 ? lift(s->exec_fd) : -1;
    int in = lift(devnull);
    if (in < 0 || out < 0 || errfd < 0 || (s->fd_3 >= 0 && three < 0))
        child_fail("fcntl");
    if (dup2(in, 0) < 0 || dup2(out, 1) < 0 || dup2(errfd, 2) < 0)
        child_fail("dup2");
    if (three >= 0 && dup2(three, 3) < 0)
        child_fail("dup2");
    /* The executable's descriptor goes to 4 (close-on-exec: execveat
     * needs it only until the new image is mapped). */
    int keep = three >= 0 ? 4 : 3;
    if (exe >= 0) {
        if (dup3(exe, keep, O_CLOEXEC) < 0)
            child_fail("dup3");
        keep++;
    }
#ifdef SYS_close_range
    if (syscall(SYS_close_range, (unsigned)keep, ~0u, 0) != 0)
#endif
    {
        for (int fd = keep; fd < 1024; fd++)
            close(fd);
    }
    if (s->mem_limit > 0) {
        struct rlimit rl = { (rlim_t)s->mem_limit, (rlim_t)s->mem_limit };
        if (setrlimit(RLIMIT_AS, &rl) != 0)
            child_fail("setrlimit");
    }
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    struct sigaction dfl;
    memset(&dfl, 0, sizeof dfl);
    dfl.sa_handler = SIG_DFL;
    for (int sig = 1; sig < NSIG; sig++)
        sigaction(sig, &dfl, NULL);
    if (exe >= 0)
        syscall(SYS_execveat, keep - 1, "", (char *const *)s->argv,
                environ, AT_EMPTY_PATH);
    else
        execve(s->argv[0], (char *const *)s->argv, environ);
    child_fail("execve");
}

int dls_proc_spawn(const dls_spawn *s, pid_t *pid, int *pidfd, dl_err *err)
{
    *pid = -1;
    *pidfd = -1;
    int devnull = open("/dev/null", O_RDWR | O_CLOEXEC);
    if (devnull < 0)
        return dl_err_set(err, DL_EIO, "/dev/null: %s", strerror(errno));
    pid_t parent = getpid();
    pid_t p = fork();
    if (p == 0)
        child(s, devnull, parent);
    int e = errno;
    close(devnull);
    if (p < 0)
        return dl_err_set(err, DL_EIO, "fork: %s", strerror(e));
    *pid = p;
#ifdef SYS_pidfd_open
    long fd = syscall(SYS_pidfd_open, p, 0);
    if (fd >= 0) {
        fcntl((int)fd, F_SETFD, FD_CLOEXEC);
        *pidfd = (int)fd;
    }
#endif
    return DL_OK;
}

const char *dls_signal_name(int sig, char *buf, size_t size)
{
    static const struct { int sig; const char *name; } names[] = {
        { SIGHUP, "SIGHUP" }, { SIGINT, "SIGINT" }, { SIGQUIT, "SIGQUIT" },
        { SIGILL, "SIGILL" }, { SIGTRAP, "SIGTRAP" },
        { SIGABRT, "SIGABRT" }, { SIGBUS, "SIGBUS" }, { SIGFPE, "SIGFPE" },
        { SIGKILL, "SIGKILL" }, { SIGUSR1, "SIGUSR1" },
        { SIGSEGV, "SIGSEGV" }, { SIGUSR2, "SIGUSR2" },
        { SIGPIPE, "SIGPIPE" }, { SIGALRM, "SIGALRM" },
        { SIGTERM, "SIGTERM" }, { SIGXCPU, "SIGXCPU" },
        { SIGXFSZ, "SIGXFSZ" }, { SIGSYS, "SIGSYS" },
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (names[i].sig == sig)
            return names[i].name;
    snprintf(buf, size, "signal %d", sig);
    return buf;
}

int dls_parse_progress(const char *line, char *phase, size_t size,
                       double *fraction)
{
    if (strncmp(line, "progress ", 9) != 0)
        return 0;
    const char *p = line + 9, *sp = strchr(p, ' ');
    if (sp == NULL || sp == p || (size_t)(sp - p) >= size)
        return 0;
    char *end;
    double f = strtod(sp + 1, &end);
    if (end == sp + 1 || (*end != '\0' && *end != '\n') || !(f == f))
        return 0;
    memcpy(phase, p, (size_t)(sp - p));
    phase[sp - p] = '\0';
    *fraction = f < 0 ? 0 : (f > 1 ? 1 : f);
    return 1;
}

static int mentions_oom(const char *s)
{
    return s != NULL && (strstr(s, "out of memory") != NULL ||
                         strstr(s, "bad_alloc") != NULL ||
                         strstr(s, "Cannot allocate memory") != NULL);
}

int dls_describe_exit(const dls_exit *e, char *detail, size_t size)
{
    char sb[32];
    const char *line = e->last_line ? e->last_line : "";
    if (e->killed_for_time) {
        snprintf(detail, size, "time limit of %g s exceeded",
                 e->time_limit);
        return DLS_END_TIME;
    }
    if (WIFEXITED(e->wstatus) && WEXITSTATUS(e->wstatus) == 0) {
        snprintf(detail, size, "ok");
        return DLS_END_OK;
    }
    /* An address-space limit shows as a failed allocation: a clean "out of
     * memory" exit, or an abort/segfault where C++ or a library did not
     * check; a peak RSS near the limit tells the two crash cases apart. */
    int near_limit = e->mem_limit > 0 &&
        (uint64_t)e->maxrss_kb * 1024 * 2 >= e->mem_limit;
    if (WIFEXITED(e->wstatus)) {
        int code = WEXITSTATUS(e->wstatus);
        if (e->mem_limit > 0 && mentions_oom(line)) {
            snprintf(detail, size, "memory limit of %llu bytes exceeded "
                     "(%s)", (unsigned long long)e->mem_limit, line);
            return DLS_END_MEMORY;
        }
        snprintf(detail, size, "worker exited with status %d%s%s", code,
                 line[0] ? ": " : "", line);
        return DLS_END_EXIT;
    }
    int sig = WIFSIGNALED(e->wstatus) ? WTERMSIG(e->wstatus) : 0;
    const char *name = dls_signal_name(sig, sb, sizeof sb);
    if ((sig == SIGABRT || sig == SIGSEGV || sig == SIGBUS) &&
        (near_limit || (e->mem_limit > 0 && mentions_oom(line)))) {
        snprintf(detail, size, "memory limit of %llu bytes exceeded "
                 "(worker killed by signal %d (%s))",
                 (unsigned long long)e->mem_limit, sig, name);
        return DLS_END_MEMORY;
    }
    snprintf(detail, size, "worker killed by signal %d (%s)", sig, name);
    return DLS_END_SIGNAL;
}
