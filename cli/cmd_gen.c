/* cmd_gen.c: `desliver gen KIND N [--jitter A] [--periodic] [--seed S]
 * [-o FILE]`: a deterministic point set as JSON (or .node by the output
 * extension), to stdout without -o. */
#include "cli.h"

#include <stdlib.h>
#include <string.h>

#include "gen.h"
#include "json_out.h"
#include "nodeele.h"


static const char USAGE[] =
    "desliver gen {grid|jittered|poisson|uniform|box} N [--jitter A] "
    "[--periodic] [--seed S] [-o FILE]";

typedef struct gen_args {
    const char *kind, *count, *out;
    double jitter;
    int periodic;
    uint64_t seed;
} gen_args;

static int parse(int argc, char **argv, gen_args *g)
{
    cli_args a;
    const char *opt, *pos;
    int rc = CLI_OK;
    cli_args_init(&a, argc, argv, USAGE);
    while (rc == CLI_OK && cli_args_next(&a, &opt, &pos)) {
        if (pos != NULL && g->kind == NULL)
            g->kind = pos;
        else if (pos != NULL && g->count == NULL)
            g->count = pos;
        else if (pos != NULL)
            rc = cli_usage(a.cmd, USAGE, "unexpected argument '%s'", pos);
        else if (strcmp(opt, "--jitter") == 0)
            rc = cli_parse_double(&a, &g->jitter);
        else if (strcmp(opt, "--periodic") == 0) {
            g->periodic = 1;
            rc = cli_args_flag(&a);
        }
        else if (strcmp(opt, "--seed") == 0)
            rc = cli_parse_u64(&a, &g->seed);
        else if (strcmp(opt, "-o") == 0 || strcmp(opt, "--output") == 0)
            rc = cli_args_value(&a, &g->out);
        else if (strcmp(opt, "-h") == 0 || strcmp(opt, "--help") == 0)
            return cli_help(USAGE);
        else
            rc = cli_usage(a.cmd, USAGE, "unknown option '%s'", opt);
    }
    if (rc == CLI_OK && (g->kind == NULL || g->count == NULL))
        rc = cli_usage(argv[0], USAGE, "needs a kind and a count");
    return rc;
}

/* N: an integer in [1, 2^29). */
static int parse_count(const char *s, int64_t *n)
{
    char *end;
    long long v = strtoll(s, &end, 10);
    if (end == s || *end != '\0' || v < 1 || v >= (1LL << 29))
        return cli_usage("gen", USAGE, "N = %s: expected an integer in "
                         "[1, 536870911]", s);
    *n = v;
    return CLI_OK;
}

static int write_points(const gen_args *g, const double *xyz, int32_t np)
{
    const double box[3] = {1, 1, 1};
    const char *path = g->out != NULL ? g->out : "-";
    cli_out o;
    dl_err err = {0, ""};
    int rc = cli_out_open(&o, path, &err);
    if (rc != DL_OK)
        return cli_fail(path, &err);
    if (cli_has_ext(path, ".node"))
        rc = dlj_write_node(o.f, xyz, np, g->periodic, box, &err);
    else
        rc = dlj_write_points(o.f, xyz, np, g->periodic, box, &err);
    int rc2 = cli_out_close(&o, rc == DL_OK, &err);
    return rc != DL_OK || rc2 != DL_OK ? cli_fail(path, &err) : CLI_OK;
}

int cli_gen(int argc, char **argv)
{
    gen_args g = {NULL, NULL, NULL, 0.3, 0, 0};
    int rc = parse(argc, argv, &g);
    if (rc != CLI_OK)
        return rc == CLI_HELP ? CLI_OK : rc;
    dl_gen_kind kind;
    dl_err err = {0, ""};
    int64_t n = 0;
    if (dl_gen_kind_parse(g.kind, &kind, &err) != DL_OK)
        return cli_usage("gen", USAGE, "%s", err.msg);
    if ((rc = parse_count(g.count, &n)) != CLI_OK)
        return rc;
    if (g.out != NULL && !cli_has_ext(g.out, ".json")
        && !cli_has_ext(g.out, ".node") && strcmp(g.out, "-") != 0)
        return cli_usage("gen", USAGE, "-o %s: unknown format (use .json "
                         "or .node)", g.out);
    double *xyz = NULL;
    int32_t np = 0;
    rc = dl_gen_points(kind, n, g.jitter, g.periodic, g.seed, &xyz, &np,
                       &err);
    if (rc == DL_EINPUT)   /* a bad --jitter or N: the caller's flags */
        return cli_usage("gen", USAGE, "%s", err.msg);
    if (rc != DL_OK)
        return cli_fail("gen", &err);
    rc = write_points(&g, xyz, np);
    free(xyz);
    return rc;
}
