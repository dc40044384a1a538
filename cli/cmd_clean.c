/* cmd_clean.c: `desliver clean IN [-o OUT] [options]`: reads a point set,
 * runs dl_clean and writes the mesh in the format of OUT's extension.
 * Options in the input's "options" object apply first, flags override
 * them. */
#include "cli.h"

#include <fcntl.h>
#include <stdlib.h>
#include <string.h>

#include "json_out.h"
#include "nodeele.h"
#include "vtu.h"

static const char USAGE[] =
    "desliver clean IN [-o OUT] [--max-impact F] [--target-dihedral D] "
    "[--time-limit S] [--seed S] [--threads N] [--peel|--no-peel] "
    "[--snap-box|--no-snap-box] [--pass|--no-pass] [--quiet] "
    "[--progress-fd FD]";

enum { F_IMPACT = 1, F_TARGET = 2, F_TIME = 4, F_SEED = 8, F_THREADS = 16,
       F_PEEL = 32 };
enum { OUT_JSON, OUT_VTU, OUT_NODE };

#define N_FLAGS 6

/* The value flags, in F_* bit order, for messages. */
static const char *const FLAG_NAMES[N_FLAGS] = {
    "--max-impact", "--target-dihedral", "--time-limit", "--seed",
    "--threads", "--peel"
};

typedef struct clean_args {
    const char *in, *out;
    const char *raw[N_FLAGS]; /* the text given for each flag */
    unsigned set;       /* F_* flags given */
    dl_options flags;   /* their values */
    int quiet, progress_fd, format;
    int snap_box;       /* 1 --snap-box, 0 --no-snap-box, -1 neither */
    int pass;           /* 1 --pass, 0 --no-pass, -1 neither */
} clean_args;

/* One option (opt) of the command line. */
static int parse_option(cli_args *a, const char *opt, clean_args *c)
{
    long long v = 0;
    int rc = CLI_OK;
    if (strcmp(opt, "-o") == 0 || strcmp(opt, "--output") == 0)
        return cli_args_value(a, &c->out);
    for (int k = 0; k < N_FLAGS - 1; k++)   /* the value, for messages */
        if (strcmp(opt, FLAG_NAMES[k]) == 0)
            c->raw[k] = a->inline_value != NULL ? a->inline_value
                      : a->i < a->argc ? a->argv[a->i] : "";
    if (strcmp(opt, "--max-impact") == 0) {
        c->set |= F_IMPACT;
        rc = cli_parse_double(a, &c->flags.max_impact);
    } else if (strcmp(opt, "--target-dihedral") == 0) {
        c->set |= F_TARGET;
        rc = cli_parse_double(a, &c->flags.target_dihedral);
    } else if (strcmp(opt, "--time-limit") == 0) {
        c->set |= F_TIME;
        rc = cli_parse_double(a, &c->flags.time_limit);
    } else if (strcmp(opt, "--seed") == 0) {
        c->set |= F_SEED;
        rc = cli_parse_u64(a, &c->flags.seed);
    } else if (strcmp(opt, "--threads") == 0) {
        rc = cli_parse_int(a, 0, 1024, &v);
        c->flags.threads = (int)v;
        c->set |= F_THREADS;
    } else if (strcmp(opt, "--peel") == 0 || strcmp(opt, "--no-peel") == 0) {
        c->flags.peel = strcmp(opt, "--peel") == 0;
        c->set |= F_PEEL;
        rc = cli_args_flag(a);
    } else if (strcmp(opt, "--snap-box") == 0 ||
               strcmp(opt, "--no-snap-box") == 0) {
        c->snap_box = strcmp(opt, "--snap-box") == 0;
        rc = cli_args_flag(a);
    } else if (strcmp(opt, "--pass") == 0 || strcmp(opt, "--no-pass") == 0) {
        c->pass = strcmp(opt, "--pass") == 0;
        rc = cli_args_flag(a);
    } else if (strcmp(opt, "--quiet") == 0 || strcmp(opt, "-q") == 0) {
        c->quiet = 1;
        rc = cli_args_flag(a);
    } else if (strcmp(opt, "--progress-fd") == 0) {
        rc = cli_parse_int(a, 0, 1 << 20, &v);
        c->progress_fd = (int)v;
        if (rc == CLI_OK && fcntl(c->progress_fd, F_GETFD) == -1)
            rc = cli_usage(a->cmd, USAGE, "--progress-fd %d: not an open "
                           "file descriptor", c->progress_fd);
    } else {
        rc = cli_usage(a->cmd, USAGE, "unknown option '%s'", opt);
    }
    return rc;
}

static void apply_flags(const clean_args *c, dl_options *o)
{
    if (c->set & F_IMPACT)
        o->max_impact = c->flags.max_impact;
    if (c->set & F_TARGET)
        o->target_dihedral = c->flags.target_dihedral;
    if (c->set & F_TIME)
        o->time_limit = c->flags.time_limit;
    if (c->set & F_SEED)
        o->seed = c->flags.seed;
    if (c->set & F_THREADS)
        o->threads = c->flags.threads;
    if (c->set & F_PEEL)
        o->peel = c->flags.peel;
    if (c->snap_box >= 0)
        o->snap_box = c->snap_box;
    if (c->pass >= 0)
        o->pass = c->pass;
}

/* Flag values must be valid on their own (a usage error, exit 2), and the
 * output extension known, before any work is done. */
static int check_args(const char *cmd, clean_args *c)
{
    dl_options o;
    dl_err err = {0, ""};
    if (c->in == NULL)
        return cli_usage(cmd, USAGE, "needs an input file ('-': stdin)");
    for (int k = 0; k < N_FLAGS; k++) {   /* each flag alone, to name it */
        clean_args one = *c;
        one.set &= 1u << k;
        dl_options_default(&o);
        apply_flags(&one, &o);
        if (dl_options_validate(&o, &err) != DL_OK) {
            const char *why = strchr(err.msg, ':');
            return cli_usage(cmd, USAGE, "%s %s%s", FLAG_NAMES[k],
                             c->raw[k] ? c->raw[k] : "",
                             why ? why : err.msg);
        }
    }
    const char *out = c->out != NULL ? c->out : "-";
    if (strcmp(out, "-") == 0 || cli_has_ext(out, ".json"))
        c->format = OUT_JSON;
    else if (cli_has_ext(out, ".vtu"))
        c->format = OUT_VTU;
    else if (cli_has_ext(out, ".node") || cli_has_ext(out, ".ele"))
        c->format = OUT_NODE;
    else
        return cli_usage(cmd, USAGE, "-o %s: unknown output format (use "
                         ".json, .vtu, .node or .ele)", out);
    return CLI_OK;
}

static int parse(int argc, char **argv, clean_args *c)
{
    cli_args a;
    const char *opt, *pos;
    int rc = CLI_OK;
    cli_args_init(&a, argc, argv, USAGE);
    while (rc == CLI_OK && cli_args_next(&a, &opt, &pos)) {
        if (pos != NULL && c->in == NULL)
            c->in = pos;
        else if (pos != NULL)
            rc = cli_usage(a.cmd, USAGE, "unexpected argument '%s'", pos);
        else if (strcmp(opt, "-h") == 0 || strcmp(opt, "--help") == 0)
            return cli_help(USAGE);
        else
            rc = parse_option(&a, opt, c);
    }
    return rc == CLI_OK ? check_args(argv[0], c) : rc;
}

/* Writes one output file with the writer chosen by which. */
static int write_one(const char *path, int which, const dl_result *r,
                     const double *orig)
{
    cli_out o;
    dl_err err = {0, ""};
    int rc = cli_out_open(&o, path, &err);
    if (rc != DL_OK)
        return cli_fail(path, &err);
    const dl_mesh *m = &r->mesh;
    if (which == 0)
        rc = dlj_write_result(o.f, r, &err);
    else if (which == 1)
        rc = dlj_write_vtu(o.f, m, orig, &err);
    else if (which == 2)
        rc = dlj_write_node(o.f, m->xyz, m->np, m->periodic, m->box, &err);
    else
        rc = dlj_write_ele(o.f, m, &err);
    int rc2 = cli_out_close(&o, rc == DL_OK, &err);
    return rc != DL_OK || rc2 != DL_OK ? cli_fail(path, &err) : CLI_OK;
}

static int write_output(const clean_args *c, const dl_result *r,
                        const double *orig)
{
    const char *out = c->out != NULL ? c->out : "-";
    if (c->format != OUT_NODE)
        return write_one(out, c->format == OUT_JSON ? 0 : 1, r, orig);
    char *node = cli_sibling(out, ".node"), *ele = cli_sibling(out, ".ele");
    int rc = node == NULL || ele == NULL
           ? cli_error(CLI_FAIL, out, "out of memory")
           : write_one(node, 2, r, orig);
    if (rc == CLI_OK)
        rc = write_one(ele, 3, r, orig);
    free(node);
    free(ele);
    return rc;
}

static void summary(const char *in, const dl_result *r)
{
    fprintf(stderr, "desliver: %s: %d points, %lld tets; min dihedral "
            "%.2f -> %.2f deg; below 10 deg %lld -> %lld; max impact %.3f; "
            "moved %d, peeled %d; %.2f s\n", in, (int)r->mesh.np,
            (long long)r->after.n_tets, r->before.min_dihedral.min,
            r->after.min_dihedral.min, (long long)r->before.below[1],
            (long long)r->after.below[1], r->max_impact_used, (int)r->n_moved,
            (int)r->n_peeled, r->seconds_total);
}

int cli_clean(int argc, char **argv)
{
    clean_args c;
    memset(&c, 0, sizeof c);
    c.progress_fd = -1;
    c.snap_box = -1;
    c.pass = -1;
    int rc = parse(argc, argv, &c);
    if (rc != CLI_OK)
        return rc == CLI_HELP ? CLI_OK : rc;
    dlj_doc doc;
    dl_err err = {0, ""};
    if (cli_read_input(c.in, &doc, &err) != DL_OK)
        return cli_fail(c.in, &err);
    apply_flags(&c, &doc.opt);
    cli_progress prog;
    cli_progress_init(&prog, c.quiet, c.progress_fd);
    doc.opt.progress = cli_progress_cb;
    doc.opt.progress_ctx = &prog;
    dl_result res;
    rc = dlj_doc_validate(&doc, &err);
    if (rc == DL_OK)
        rc = dl_clean(doc.mesh.xyz, doc.mesh.np, &doc.opt, &res, &err);
    cli_progress_done(&prog);
    if (rc != DL_OK) {
        dlj_doc_free(&doc);
        return cli_fail(c.in, &err);
    }
    rc = write_output(&c, &res, doc.mesh.xyz);
    if (rc == CLI_OK && !c.quiet)
        summary(c.in, &res);
    dl_result_free(&res);
    dlj_doc_free(&doc);
    return rc;
}
