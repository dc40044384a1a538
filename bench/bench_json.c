/* bench_json.c: cost of the JSON wire format next to the geometry.
 * Usage: bench_json [FAMILY {periodic|bounded} N] [--target D]
 *        [--time-limit S] [--threads T] [--max-impact F] [--no-pass]
 *        [--snap-box|--no-snap-box] [--tsv] [--header]
 * (default: jittered periodic 1000000). Times, in memory (open_memstream,
 * so the disk does not enter the figures): printing the input point set,
 * parsing it back, validating it, the clean itself, printing the full
 * result (mesh + quality) and parsing that back as `stats` would. The
 * ratios relate the I/O a `desliver clean in.json -o out.json` does (parse
 * the input, print the output) to the clean's own time. The round trips are
 * checked (same bits, same counts) so a fast but wrong parser cannot pass. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clean.h"
#include "err.h"
#include "gen.h"
#include "json_in.h"
#include "json_out.h"

#define GEN_SEED 7
#define JITTER 0.3

typedef struct args {
    const char *family;
    dl_gen_kind kind;
    int periodic;
    int64_t n;
    dl_options opt;
    int tsv, header;
} args;

typedef struct timings {
    size_t in_bytes, out_bytes;
    double print_in, parse_in, validate_in, clean, print_out, parse_out;
    int32_t np;
    int32_t nt;
} timings;

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void usage(void)
{
    fprintf(stderr, "usage: bench_json [{jittered|poisson|grid|uniform|box} "
            "{periodic|bounded} N] [--target D]\n"
            "       [--time-limit S] [--threads T] [--max-impact F] "
            "[--no-pass]\n"
            "       [--snap-box|--no-snap-box] [--tsv] [--header]\n");
}

static int parse_option(args *a, const char *name, const char *val)
{
    char *end;
    if (val == NULL) {
        fprintf(stderr, "bench_json: %s needs a value\n", name);
        return -1;
    }
    errno = 0;
    double v = strtod(val, &end);
    if (errno != 0 || end == val || *end != '\0') {
        fprintf(stderr, "bench_json: %s %s: not a number\n", name, val);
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
    else {
        fprintf(stderr, "bench_json: unknown option %s\n", name);
        return -1;
    }
    return 0;
}

static int parse_positional(args *a, int pos, const char *s)
{
    dl_err err = {0};
    if (pos == 0) {
        a->family = s;
        if (dl_gen_kind_parse(s, &a->kind, &err) == DL_OK)
            return 0;
        fprintf(stderr, "bench_json: %s\n", err.msg);
        return -1;
    }
    if (pos == 1) {
        a->periodic = strcmp(s, "periodic") == 0;
        return a->periodic || strcmp(s, "bounded") == 0 ? 0 : -1;
    }
    if (pos == 2) {
        a->n = strtoll(s, NULL, 10);
        return a->n >= 4 ? 0 : -1;
    }
    return -1;
}

static int parse_args(int argc, char **argv, args *a)
{
    memset(a, 0, sizeof *a);
    dl_options_default(&a->opt);
    a->family = "jittered";
    a->kind = DL_GEN_JITTERED;
    a->periodic = 1;
    a->n = 1000000;
    int pos = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--tsv") == 0)
            a->tsv = 1;
        else if (strcmp(argv[i], "--header") == 0)
            a->header = 1;
        else if (strcmp(argv[i], "--no-pass") == 0)
            a->opt.pass = 0;
        else if (strcmp(argv[i], "--snap-box") == 0 ||
                 strcmp(argv[i], "--no-snap-box") == 0)
            a->opt.snap_box = strcmp(argv[i], "--snap-box") == 0;
        else if (strncmp(argv[i], "--", 2) == 0) {
            if (parse_option(a, argv[i], i + 1 < argc ? argv[i + 1] : NULL))
                return -1;
            i++;
        } else if (parse_positional(a, pos++, argv[i]) != 0)
            return -1;
    }
    if (pos != 0 && pos != 3)
        return -1;
    a->opt.periodic = a->periodic;
    dl_err err = {0};
    if (dl_options_validate(&a->opt, &err) != DL_OK) {
        fprintf(stderr, "bench_json: %s\n", err.msg);
        return -1;
    }
    return 0;
}

/* Prints the input point set into a memory buffer *buf, then parses it
 * back into doc and checks every coordinate kept its bits. */
static int input_round_trip(const double *xyz, int32_t np, const args *a,
                            char **buf, dlj_doc *doc, timings *t)
{
    static const double box[3] = {1, 1, 1};
    dl_err err = {0};
    size_t len = 0;
    FILE *f = open_memstream(buf, &len);
    if (f == NULL)
        return -1;
    double t0 = now_seconds();
    int rc = dlj_write_points(f, xyz, np, a->periodic, box, &err);
    rc = fclose(f) != 0 && rc == DL_OK ? DL_EIO : rc;
    t->print_in = now_seconds() - t0;
    t->in_bytes = len;
    if (rc != DL_OK) {
        fprintf(stderr, "bench_json: write points: %s\n", err.msg);
        return -1;
    }
    t0 = now_seconds();
    rc = dlj_parse(*buf, len, doc, &err);
    t->parse_in = now_seconds() - t0;
    if (rc != DL_OK) {
        fprintf(stderr, "bench_json: parse points: %s\n", err.msg);
        return -1;
    }
    if (doc->mesh.np != np ||
        memcmp(doc->mesh.xyz, xyz, 3 * (size_t)np * sizeof *xyz) != 0) {
        fprintf(stderr, "bench_json: points changed in the round trip\n");
        return -1;
    }
    t0 = now_seconds();
    rc = dlj_doc_validate(doc, &err);
    t->validate_in = now_seconds() - t0;
    if (rc != DL_OK) {
        fprintf(stderr, "bench_json: validate: %s\n", err.msg);
        return -1;
    }
    return 0;
}

/* Prints the clean's full result into memory and parses it back as a
 * mesh; the tet count must survive. */
static int output_round_trip(const dl_result *res, timings *t)
{
    dl_err err = {0};
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (f == NULL)
        return -1;
    double t0 = now_seconds();
    int rc = dlj_write_result(f, res, &err);
    rc = fclose(f) != 0 && rc == DL_OK ? DL_EIO : rc;
    t->print_out = now_seconds() - t0;
    t->out_bytes = len;
    if (rc != DL_OK) {
        fprintf(stderr, "bench_json: write result: %s\n", err.msg);
        free(buf);
        return -1;
    }
    dlj_doc doc;
    t0 = now_seconds();
    rc = dlj_parse(buf, len, &doc, &err);
    t->parse_out = now_seconds() - t0;
    free(buf);
    if (rc != DL_OK) {
        fprintf(stderr, "bench_json: parse result: %s\n", err.msg);
        return -1;
    }
    int same = doc.has_tets && doc.mesh.nt == res->mesh.nt &&
               doc.mesh.np == res->mesh.np;
    dlj_doc_free(&doc);
    if (!same) {
        fprintf(stderr, "bench_json: mesh changed in the round trip\n");
        return -1;
    }
    return 0;
}

static int run(const args *a, timings *t)
{
    double *xyz = NULL;
    dl_err err = {0};
    if (dl_gen_points(a->kind, a->n, JITTER, a->periodic, GEN_SEED, &xyz,
                      &t->np, &err) != DL_OK) {
        fprintf(stderr, "bench_json: gen: %s\n", err.msg);
        return -1;
    }
    char *buf = NULL;
    dlj_doc doc;
    memset(&doc, 0, sizeof doc);
    int rc = input_round_trip(xyz, t->np, a, &buf, &doc, t);
    free(buf);
    free(xyz);
    dl_result res;
    if (rc == 0) {
        double t0 = now_seconds();
        int crc = dl_clean(doc.mesh.xyz, doc.mesh.np, &a->opt, &res, &err);
        t->clean = now_seconds() - t0;
        if (crc != DL_OK) {
            fprintf(stderr, "bench_json: dl_clean: %s\n", err.msg);
            rc = -1;
        }
    }
    dlj_doc_free(&doc);
    if (rc != 0)
        return -1;
    t->nt = res.mesh.nt;
    rc = output_round_trip(&res, t);
    dl_result_free(&res);
    return rc;
}

static void print_header(int tsv)
{
    if (tsv)
        printf("family\tperiodic\tn\ttets\tin_MB\tout_MB\tprint_in_s"
               "\tparse_in_s\tvalidate_in_s\tclean_s\tprint_out_s"
               "\tparse_out_s\tparse_in_ratio\tprint_out_ratio"
               "\tio_ratio\n");
    else
        printf("%-8s %-8s %8s %8s %7s %7s %8s %8s %8s %8s %8s %8s %7s\n",
               "family", "per", "n", "tets", "in_MB", "out_MB", "print_in",
               "parse_in", "validate", "clean", "prnt_out", "prse_out",
               "io/cln");
}

static void print_row(const args *a, const timings *t)
{
    double in_mb = t->in_bytes / 1048576.0;
    double out_mb = t->out_bytes / 1048576.0;
    double c = t->clean > 0 ? t->clean : 1e-300;
    double io = (t->parse_in + t->print_out) / c;
    const char *per = a->periodic ? "periodic" : "bounded";
    if (a->tsv) {
        printf("%s\t%s\t%d\t%d\t%.1f\t%.1f\t%.4f\t%.4f\t%.4f\t%.4f\t%.4f"
               "\t%.4f\t%.4f\t%.4f\t%.4f\n", a->family, per, t->np, t->nt,
               in_mb, out_mb, t->print_in, t->parse_in, t->validate_in,
               t->clean, t->print_out, t->parse_out, t->parse_in / c,
               t->print_out / c, io);
        return;
    }
    printf("%-8s %-8s %8d %8d %7.1f %7.1f %8.3f %8.3f %8.3f %8.3f %8.3f "
           "%8.3f %7.3f\n", a->family, per, t->np, t->nt, in_mb, out_mb,
           t->print_in, t->parse_in, t->validate_in, t->clean, t->print_out,
           t->parse_out, io);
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
    timings t;
    memset(&t, 0, sizeof t);
    if (run(&a, &t) != 0)
        return 1;
    print_row(&a, &t);
    return 0;
}
