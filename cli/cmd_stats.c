/* cmd_stats.c: `desliver stats FILE [--json]`: the quality of a mesh
 * (.json, .vtu, .node/.ele) as a table and a text histogram of the min
 * dihedral angle, or as the quality JSON object. A JSON point set without
 * tetrahedra gets the quality of its Delaunay triangulation. */
#include "cli.h"

#include <string.h>

#include "json_out.h"
#include "orient.h"
#include "validate.h"

static const char USAGE[] = "desliver stats FILE [--json]";

#define BAR 50        /* width of the longest histogram bar */
#define GROUP 5       /* degrees per printed histogram row */

static void row(const char *name, const dl_stat *s)
{
    printf("  %-18s %14.6g %14.6g %14.6g\n", name, s->min, s->max, s->mean);
}

static void histogram(const dl_quality *q)
{
    int64_t rows[DL_HIST_DIHEDRAL / GROUP], top = 0;
    for (int r = 0; r < DL_HIST_DIHEDRAL / GROUP; r++) {
        rows[r] = 0;
        for (int k = 0; k < GROUP; k++)
            rows[r] += q->hist_dihedral[r * GROUP + k];
        if (rows[r] > top)
            top = rows[r];
    }
    printf("min dihedral angle histogram (%d-degree bins):\n", GROUP);
    for (int r = 0; r < DL_HIST_DIHEDRAL / GROUP; r++) {
        int len = top > 0 ? (int)((double)rows[r] * BAR / (double)top + 0.5)
                          : 0;
        if (len == 0 && rows[r] > 0)
            len = 1;   /* a few slivers must stay visible */
        printf("  %2d-%2d | %-*.*s %lld\n", r * GROUP, (r + 1) * GROUP, BAR,
               len, "##################################################",
               (long long)rows[r]);
    }
}

static void table(const dl_mesh *m, const dl_quality *q, int64_t flipped)
{
    if (m->periodic)
        printf("points %d, periodic in the box %.17g x %.17g x %.17g\n",
               (int)m->np, m->box[0], m->box[1], m->box[2]);
    else
        printf("points %d, bounded\n", (int)m->np);
    printf("tetrahedra %lld\n", (long long)q->n_tets);
    if (flipped > 0)
        printf("  (%lld were negatively oriented in the file and were "
               "reoriented)\n", (long long)flipped);
    printf("  %-18s %14s %14s %14s\n", "measure", "min", "max", "mean");
    row("min dihedral (deg)", &q->min_dihedral);
    row("max dihedral (deg)", &q->max_dihedral);
    row("sigma", &q->sigma);
    row("sigma normalized", &q->sigma_norm);
    row("radius-edge", &q->rho);
    for (int i = 0; i < DL_N_THRESHOLDS; i++) {
        double pct = q->n_tets ? 100.0 * (double)q->below[i]
                                 / (double)q->n_tets : 0.0;
        printf("  min dihedral < %2g deg: %lld (%.3f%%)\n",
               dl_quality_threshold(i), (long long)q->below[i], pct);
    }
    histogram(q);
}

/* A point set: its Delaunay triangulation replaces it. */
static int triangulate(dl_mesh *m, dl_err *err)
{
    dl_mesh d;
    int rc = dl_validate_points(m->xyz, m->np, m->periodic, m->box, err);
    if (rc == DL_OK)
        rc = dl_delaunay(m->xyz, m->np, m->periodic, m->box, &d, err);
    if (rc != DL_OK)
        return rc;
    dl_mesh_free(m);
    *m = d;
    return DL_OK;
}

static int parse(int argc, char **argv, const char **file, int *json)
{
    cli_args a;
    const char *opt, *pos;
    int rc = CLI_OK;
    cli_args_init(&a, argc, argv, USAGE);
    while (rc == CLI_OK && cli_args_next(&a, &opt, &pos)) {
        if (pos != NULL && *file == NULL)
            *file = pos;
        else if (pos != NULL)
            rc = cli_usage(a.cmd, USAGE, "unexpected argument '%s'", pos);
        else if (strcmp(opt, "--json") == 0) {
            *json = 1;
            rc = cli_args_flag(&a);
        }
        else if (strcmp(opt, "-h") == 0 || strcmp(opt, "--help") == 0)
            return cli_help(USAGE);
        else
            rc = cli_usage(a.cmd, USAGE, "unknown option '%s'", opt);
    }
    if (rc == CLI_OK && *file == NULL)
        rc = cli_usage(argv[0], USAGE, "needs a mesh file ('-': stdin)");
    return rc;
}

int cli_stats(int argc, char **argv)
{
    const char *file = NULL;
    int json = 0, has_tets;
    int rc = parse(argc, argv, &file, &json);
    if (rc != CLI_OK)
        return rc == CLI_HELP ? CLI_OK : rc;
    dl_mesh m;
    dl_err err = {0, ""};
    rc = cli_read_mesh(file, &m, &has_tets, &err);
    if (rc == DL_OK && !has_tets)
        rc = triangulate(&m, &err);
    if (rc == DL_OK)
        rc = dl_mesh_validate(&m, &err);
    if (rc != DL_OK) {
        dl_mesh_free(&m);
        return cli_fail(file, &err);
    }
    int64_t flipped = dlj_mesh_orient(&m);
    dl_quality q;
    dl_mesh_quality(&m, &q);
    if (!json)
        table(&m, &q, flipped);
    dl_mesh_free(&m);
    if (!json) {
        fflush(stdout);
        return ferror(stdout) ? cli_error(CLI_FAIL, "stdout", "write "
                                          "failed") : CLI_OK;
    }
    if (dlj_write_quality(stdout, &q, &err) != DL_OK)
        return cli_fail("stdout", &err);
    return CLI_OK;
}
