/* bench_clean.c: one benchmark case of the sliver-removal engine against
 * TetGen's plain Delaunay of the same points, measured in the same run.
 * Usage: bench_clean FAMILY {periodic|bounded} N [--target D]
 *        [--time-limit S] [--threads T] [--max-impact F] [--seed S]
 *        [--tg-repeat R] [--no-probe] [--no-pass] [--snap-box|--no-snap-box]
 *        [--tsv] [--header]
 * FAMILY: jittered (jitter 0.3 cell) or poisson (or grid, uniform).
 * TetGen has no periodic mode, so for periodic sets the reference is TetGen's
 * plain (bounded) Delaunay of the same N points: the same work as the bulk
 * Delaunay a periodic engine has to beat, without the copies. --no-probe
 * makes the repair insert every candidate (dl_options.probe = 0): the same
 * output, for the probe's own speed-up. --no-pass skips the paper's pass
 * (dl_options.pass = 0).
 * Each measurement runs in its own forked child, so that its peak RSS
 * (VmHWM read right after dl_clean returns, else wait4's ru_maxrss) is that
 * computation's alone; results come back through a pipe. For bounded sets
 * the child then also splits the bad output tets into those touching the
 * convex hull and the rest (not timed). */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "clean.h"
#include "err.h"
#include "gen.h"
#include "quality.h"
#include "../tests/oracle/tetgen_bridge.h"

#define GEN_SEED 7
#define JITTER 0.3

typedef struct args {
    const char *family;
    dl_gen_kind kind;
    int periodic;
    int64_t n;
    dl_options opt;
    int tsv, header;
    int tg_repeat;  /* TetGen runs, best kept; 0: 3 up to 200k points, 1
                       above */
} args;

/* What a child sends back; plain data, same binary on both ends. */
typedef struct tg_out {
    int ok;
    int32_t nt;
    double seconds;
} tg_out;

typedef struct clean_out {
    int ok;
    char msg[DL_ERR_MSG + 32];
    double wall;
    int64_t nt_before, nt_after;
    double min_before, min_after;
    int64_t below5[2], below10[2];
    int32_t n_peeled, n_moved, rounds, moves;
    int threads;
    double impact;
    double seconds[DL_N_PHASES];
    char stop[16];          /* repair_stop: target, converged, ... */
    long hwm_kb;            /* VmHWM right after dl_clean, 0 if unknown */
    /* Bounded output only (else -1): where the bad tets are. "Deep" tets
     * have no vertex on the output's convex hull. */
    double min_deep;
    int64_t below10_hull, below10_deep;
} clean_out;

/* A face of the output mesh: its three vertices packed into a key. */
typedef struct face {
    uint64_t key;
    int32_t tet;
} face;

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void usage(void)
{
    fprintf(stderr, "usage: bench_clean {jittered|poisson|grid|uniform|box} "
            "{periodic|bounded} N [--target D] [--time-limit S]\n"
            "       [--threads T] [--max-impact F] [--seed S] "
            "[--tg-repeat R] [--no-probe] [--no-pass]\n"
            "       [--snap-box|--no-snap-box] [--tsv] [--header]\n");
}

static int parse_double(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return errno == 0 && end != s && *end == '\0';
}

static int parse_option(args *a, const char *name, const char *val)
{
    double v;
    if (val == NULL || !parse_double(val, &v)) {
        fprintf(stderr, "bench_clean: %s needs a number\n", name);
        return -1;
    }
    if (strcmp(name, "--tg-repeat") == 0 && !(v >= 1 && v <= 100)) {
        fprintf(stderr, "bench_clean: --tg-repeat %s: must be 1..100\n",
                val);
        return -1;
    }
    if (strcmp(name, "--target") == 0)
        a->opt.target_dihedral = v;
    else if (strcmp(name, "--time-limit") == 0)
        a->opt.time_limit = v;
    else if (strcmp(name, "--threads") == 0)
        a->opt.threads = (int)v;
    else if (strcmp(name, "--max-impact") == 0)
        a->opt.max_impact = v;
    else if (strcmp(name, "--seed") == 0)
        a->opt.seed = (uint64_t)v;
    else if (strcmp(name, "--tg-repeat") == 0)
        a->tg_repeat = (int)v;
    else {
        fprintf(stderr, "bench_clean: unknown option %s\n", name);
        return -1;
    }
    return 0;
}

static int parse_args(int argc, char **argv, args *a)
{
    dl_err err = {0};
    memset(a, 0, sizeof *a);
    dl_options_default(&a->opt);
    int pos = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--tsv") == 0)
            a->tsv = 1;
        else if (strcmp(argv[i], "--header") == 0)
            a->header = 1;
        else if (strcmp(argv[i], "--no-pass") == 0)
            a->opt.pass = 0;
        else if (strcmp(argv[i], "--no-probe") == 0)
            a->opt.probe = 0;
        else if (strcmp(argv[i], "--snap-box") == 0)
            a->opt.snap_box = 1;
        else if (strcmp(argv[i], "--no-snap-box") == 0)
            a->opt.snap_box = 0;
        else if (strncmp(argv[i], "--", 2) == 0) {
            if (parse_option(a, argv[i], i + 1 < argc ? argv[i + 1] : NULL))
                return -1;
            i++;
        } else if (pos == 0) {
            a->family = argv[i];
            if (dl_gen_kind_parse(argv[i], &a->kind, &err) != DL_OK) {
                fprintf(stderr, "bench_clean: %s\n", err.msg);
                return -1;
            }
            pos++;
        } else if (pos == 1) {
            if (strcmp(argv[i], "periodic") != 0 &&
                strcmp(argv[i], "bounded") != 0) {
                fprintf(stderr, "bench_clean: '%s': expected periodic or "
                        "bounded\n", argv[i]);
                return -1;
            }
            a->periodic = strcmp(argv[i], "periodic") == 0;
            pos++;
        } else if (pos == 2) {
            a->n = strtoll(argv[i], NULL, 10);
            pos++;
        } else
            return -1;
    }
    if (a->header && pos == 0)
        return 0;
    if (pos != 3 || a->n < 4)
        return -1;
    a->opt.periodic = a->periodic;
    if (dl_options_validate(&a->opt, &err) != DL_OK) {
        fprintf(stderr, "bench_clean: %s\n", err.msg);
        return -1;
    }
    return 0;
}

static int write_all(int fd, const void *buf, size_t len)
{
    const char *p = buf;
    while (len > 0) {
        ssize_t w = write(fd, p, len);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        p += w;
        len -= (size_t)w;
    }
    return 0;
}

static int read_all(int fd, void *buf, size_t len)
{
    char *p = buf;
    while (len > 0) {
        ssize_t r = read(fd, p, len);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return -1;
        p += r;
        len -= (size_t)r;
    }
    return 0;
}

/* Best of `repeat` runs: the machine is shared, and a short single run is
 * at the mercy of other load; the minimum is the stricter reference. */
static void child_tetgen(const double *xyz, int32_t np, int repeat,
                         tg_out *o)
{
    o->ok = 1;
    for (int i = 0; i < repeat && o->ok; i++) {
        int32_t *tets = NULL;
        double s = 0;
        o->ok = tg_delaunay(xyz, np, &tets, &o->nt, &s) == 0;
        if (i == 0 || s < o->seconds)
            o->seconds = s;
        free(tets);
    }
}

static int face_cmp(const void *a, const void *b)
{
    uint64_t x = ((const face *)a)->key, y = ((const face *)b)->key;
    return x < y ? -1 : x > y;
}

static uint64_t face_key(const int32_t *v, int skip)
{
    int32_t w[3], k = 0;
    for (int i = 0; i < 4; i++)
        if (i != skip)
            w[k++] = v[i];
    for (int i = 0; i < 2; i++)     /* sort three values */
        for (int j = 0; j < 2 - i; j++)
            if (w[j] > w[j + 1]) {
                int32_t t = w[j];
                w[j] = w[j + 1];
                w[j + 1] = t;
            }
    return (uint64_t)w[0] << 42 | (uint64_t)w[1] << 21 | (uint64_t)w[2];
}

/* Marks the vertices of faces that occur once: the convex hull of the
 * output. Returns NULL when out of memory or np >= 2^21 (key too small). */
static uint8_t *hull_vertices(const dl_mesh *m)
{
    size_t nf = 4 * (size_t)m->nt;
    face *f = m->np < (1 << 21) ? malloc(nf * sizeof *f) : NULL;
    uint8_t *hv = calloc((size_t)m->np + 1, 1);
    if (f == NULL || hv == NULL) {
        free(f);
        free(hv);
        return NULL;
    }
    for (size_t i = 0; i < nf; i++) {
        f[i].key = face_key(m->tet + 4 * (i / 4), (int)(i % 4));
        f[i].tet = (int32_t)(i / 4);
    }
    qsort(f, nf, sizeof *f, face_cmp);
    for (size_t i = 0; i < nf;) {
        size_t j = i + 1;
        while (j < nf && f[j].key == f[i].key)
            j++;
        if (j - i == 1) {
            uint64_t k = f[i].key, mask = (1u << 21) - 1;
            hv[k >> 42] = hv[(k >> 21) & mask] = hv[k & mask] = 1;
        }
        i = j;
    }
    free(f);
    return hv;
}

/* The bounded output's bad tets split by whether they touch the hull, so
 * a table can tell boundary trouble from interior trouble. */
static void hull_split(const dl_mesh *m, clean_out *o)
{
    o->min_deep = -1;
    o->below10_hull = o->below10_deep = -1;
    uint8_t *hv = m->periodic ? NULL : hull_vertices(m);
    if (hv == NULL)
        return;
    o->min_deep = 90;
    o->below10_hull = o->below10_deep = 0;
    for (int32_t t = 0; t < m->nt; t++) {
        const int32_t *v = m->tet + 4 * (size_t)t;
        double p[4][3];
        for (int k = 0; k < 4; k++)
            dl_mesh_vertex(m, t, k, p[k]);
        double q = dl_tet_min_dihedral(p[0], p[1], p[2], p[3]);
        int hull = hv[v[0]] || hv[v[1]] || hv[v[2]] || hv[v[3]];
        if (!hull && q < o->min_deep)
            o->min_deep = q;
        if (q < 10 && hull)
            o->below10_hull++;
        else if (q < 10)
            o->below10_deep++;
    }
    free(hv);
}

/* Peak resident set so far, from /proc (Linux); 0 when unavailable. */
static long vm_hwm_kb(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = 0;
    if (f == NULL)
        return 0;
    while (fgets(line, sizeof line, f) != NULL)
        if (sscanf(line, "VmHWM: %ld kB", &kb) == 1)
            break;
    fclose(f);
    return kb;
}

static void child_clean(const double *xyz, int32_t np, const dl_options *opt,
                        clean_out *o)
{
    dl_result res;
    dl_err err = {0};
    double t0 = now_seconds();
    int rc = dl_clean(xyz, np, opt, &res, &err);
    o->wall = now_seconds() - t0;
    o->hwm_kb = vm_hwm_kb();
    if (rc != DL_OK) {
        snprintf(o->msg, sizeof o->msg, "%s: %s", dl_strerror(rc), err.msg);
        return;
    }
    o->ok = 1;
    o->nt_before = res.before.n_tets;
    o->nt_after = res.after.n_tets;
    o->min_before = res.before.min_dihedral.min;
    o->min_after = res.after.min_dihedral.min;
    o->below5[0] = res.before.below[0];
    o->below5[1] = res.after.below[0];
    o->below10[0] = res.before.below[1];
    o->below10[1] = res.after.below[1];
    o->n_peeled = res.n_peeled;
    o->n_moved = res.n_moved;
    o->rounds = res.repair_rounds;
    o->moves = res.repair_moves;
    snprintf(o->stop, sizeof o->stop, "%s",
             res.repair_stop != NULL ? res.repair_stop : "?");
    o->threads = res.threads;
    o->impact = res.max_impact_used;
    memcpy(o->seconds, res.seconds, sizeof o->seconds);
    hull_split(&res.mesh, o);
    dl_result_free(&res);
}

/* Runs one measurement in a forked child; *rss_kb gets the child's peak
 * RSS. which: 0 TetGen (out is a tg_out), 1 clean (a clean_out). */
static int run_child(int which, const double *xyz, int32_t np,
                     const args *a, void *out, size_t len, long *rss_kb)
{
    int fd[2];
    if (pipe(fd) != 0)
        return -1;
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        close(fd[0]);
        memset(out, 0, len);
        if (which == 0)
            child_tetgen(xyz, np, a->tg_repeat, out);
        else
            child_clean(xyz, np, &a->opt, out);
        _exit(write_all(fd[1], out, len) == 0 ? 0 : 1);
    }
    close(fd[1]);
    int got = read_all(fd[0], out, len);
    close(fd[0]);
    int status;
    struct rusage ru;
    while (wait4(pid, &status, 0, &ru) < 0 && errno == EINTR)
        ;
    *rss_kb = ru.ru_maxrss;
    if (got != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "bench_clean: %s child failed (status %d)\n",
                which == 0 ? "TetGen" : "clean", status);
        return -1;
    }
    return 0;
}

static void print_header(int tsv)
{
    if (!tsv) {
        printf("reference: TetGen plain Delaunay of the same N points "
               "(periodic cases too: TetGen has no periodic mode)\n");
        printf("%-8s %-8s %8s %8s %8s %8s %6s %7s %7s %9s %9s %6s %6s "
               "%9s %7s %7s %8s\n", "family", "per", "n", "tets", "tg_s",
               "clean_s", "ratio", "min_bef", "min_aft", "<5 b/a",
               "<10 b/a", "peeled", "peel%", "impact", "rss_MB", "us/pt",
               "rounds");
        return;
    }
    printf("family\tperiodic\tn\ttets\ttets_before\ttetgen_tets"
           "\ttetgen_s\tclean_s\tratio"
           "\tmin_dih_before\tmin_dih_after\tbelow5_before\tbelow5_after"
           "\tbelow10_before\tbelow10_after\tpeeled\tpeeled_pct"
           "\tmax_impact_used\tmax_impact\trss_clean_kb\trss_tetgen_kb"
           "\tus_per_point\tthreads\trepair_rounds\trepair_moves\tmoved"
           "\tmin_dih_deep\tbelow10_hull\tbelow10_deep\trepair_stop");
    for (int i = 0; i < DL_N_PHASES; i++)
        printf("\t%s_s", dl_phase_name(i));
    printf("\n");
}

static void print_row(const args *a, int32_t np, const tg_out *tg,
                      long tg_rss, const clean_out *c, long c_rss)
{
    double ratio = tg->seconds > 0 ? c->wall / tg->seconds : 0;
    int64_t nt_all = c->nt_after + c->n_peeled;
    double peel_pct = nt_all > 0 ? 100.0 * c->n_peeled / nt_all : 0;
    double us = 1e6 * c->wall / np;
    const char *per = a->periodic ? "periodic" : "bounded";
    if (a->tsv) {
        printf("%s\t%s\t%d\t%lld\t%lld\t%d\t%.4f\t%.4f\t%.3f\t%.3f"
               "\t%.3f\t%lld\t%lld\t%lld\t%lld\t%d\t%.3f\t%.4f\t%.3f"
               "\t%ld\t%ld\t%.3f\t%d\t%d\t%d\t%d", a->family, per, np,
               (long long)c->nt_after,
               (long long)c->nt_before, tg->nt, tg->seconds, c->wall, ratio,
               c->min_before, c->min_after,
               (long long)c->below5[0], (long long)c->below5[1],
               (long long)c->below10[0], (long long)c->below10[1],
               c->n_peeled, peel_pct, c->impact, a->opt.max_impact, c_rss,
               tg_rss, us, c->threads, c->rounds, c->moves, c->n_moved);
        printf("\t%.3f\t%lld\t%lld\t%s", c->min_deep,
               (long long)c->below10_hull, (long long)c->below10_deep,
               c->stop);
        for (int i = 0; i < DL_N_PHASES; i++)
            printf("\t%.4f", c->seconds[i]);
        printf("\n");
        return;
    }
    char b5[32], b10[32];
    snprintf(b5, sizeof b5, "%lld/%lld", (long long)c->below5[0],
             (long long)c->below5[1]);
    snprintf(b10, sizeof b10, "%lld/%lld", (long long)c->below10[0],
             (long long)c->below10[1]);
    printf("%-8s %-8s %8d %8lld %8.3f %8.3f %6.2f %7.2f %7.2f %9s %9s %6d "
           "%6.2f %9.4f %7.1f %7.2f %8d\n", a->family, per, np,
           (long long)c->nt_after, tg->seconds, c->wall, ratio,
           c->min_before, c->min_after, b5, b10, c->n_peeled, peel_pct,
           c->impact, c_rss / 1024.0, us, c->rounds);
    printf("         phases:");
    for (int i = 0; i < DL_N_PHASES; i++)
        printf(" %s %.3f", dl_phase_name(i), c->seconds[i]);
    printf("  (threads %d, moved %d, repair moves %d, stop: %s)\n",
           c->threads, c->n_moved, c->moves, c->stop);
    if (!a->periodic)
        printf("         away from the hull: min dihedral %.2f; tets below "
               "10: %lld touch the hull, %lld do not\n", c->min_deep,
               (long long)c->below10_hull, (long long)c->below10_deep);
}

int main(int argc, char **argv)
{
    args a;
    if (parse_args(argc, argv, &a) != 0) {
        usage();
        return 2;
    }
    if (a.header)
        print_header(a.tsv);
    if (a.family == NULL)
        return 0;
    double *xyz = NULL;
    int32_t np = 0;
    dl_err err = {0};
    if (dl_gen_points(a.kind, a.n, JITTER, a.periodic, GEN_SEED, &xyz, &np,
                      &err) != DL_OK) {
        fprintf(stderr, "bench_clean: gen: %s\n", err.msg);
        return 1;
    }
    tg_out tg;
    clean_out c;
    long tg_rss = 0, c_rss = 0;
    if (a.tg_repeat == 0)
        a.tg_repeat = np <= 200000 ? 3 : 1;
    int rc = run_child(0, xyz, np, &a, &tg, sizeof tg, &tg_rss);
    if (rc == 0 && !tg.ok) {
        fprintf(stderr, "bench_clean: TetGen failed on %d points\n", np);
        rc = -1;
    }
    if (rc == 0)
        rc = run_child(1, xyz, np, &a, &c, sizeof c, &c_rss);
    if (rc == 0 && !c.ok) {
        fprintf(stderr, "bench_clean: dl_clean: %s\n", c.msg);
        rc = -1;
    }
    if (rc == 0 && c.hwm_kb > 0)
        c_rss = c.hwm_kb; /* the peak of dl_clean, not of the diagnostics */
    if (rc == 0)
        print_row(&a, np, &tg, tg_rss, &c, c_rss);
    free(xyz);
    return rc == 0 ? 0 : 1;
}
