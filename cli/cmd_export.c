/* cmd_export.c: `desliver export MESH -o OUT [--original POINTS]`: converts
 * a mesh (a result or mesh .json, .vtu, or a .node/.ele pair) to the format
 * of OUT's extension (.json, .vtu, .node/.ele; .node and .ele both write
 * the pair). The service uses it for ?format=vtu|node|ele. --original
 * names the points before cleaning, for the .vtu displacement. */
#include "cli.h"

#include <stdlib.h>
#include <string.h>

#include "json_out.h"
#include "nodeele.h"
#include "vtu.h"

static const char USAGE[] =
    "desliver export MESH -o OUT [--original POINTS]";

typedef struct export_args {
    const char *in, *out, *orig;
} export_args;

static int parse(int argc, char **argv, export_args *e)
{
    cli_args a;
    const char *opt, *pos;
    int rc = CLI_OK;
    cli_args_init(&a, argc, argv, USAGE);
    while (rc == CLI_OK && cli_args_next(&a, &opt, &pos)) {
        if (pos != NULL && e->in == NULL)
            e->in = pos;
        else if (pos != NULL)
            rc = cli_usage(a.cmd, USAGE, "unexpected argument '%s'", pos);
        else if (strcmp(opt, "-o") == 0 || strcmp(opt, "--output") == 0)
            rc = cli_args_value(&a, &e->out);
        else if (strcmp(opt, "--original") == 0)
            rc = cli_args_value(&a, &e->orig);
        else if (strcmp(opt, "-h") == 0 || strcmp(opt, "--help") == 0)
            return cli_help(USAGE);
        else
            rc = cli_usage(a.cmd, USAGE, "unknown option '%s'", opt);
    }
    if (rc == CLI_OK && (e->in == NULL || e->out == NULL))
        rc = cli_usage(argv[0], USAGE, "needs a mesh and -o OUT");
    if (rc == CLI_OK && !cli_has_ext(e->out, ".json")
        && !cli_has_ext(e->out, ".vtu") && !cli_has_ext(e->out, ".node")
        && !cli_has_ext(e->out, ".ele"))
        rc = cli_usage(argv[0], USAGE, "-o %s: unknown output format (use "
                       ".json, .vtu, .node or .ele)", e->out);
    return rc;
}

/* Writes m to path with the writer of kind ('j', 'v', 'n', 'e'). */
static int write_as(const char *path, int kind, const dl_mesh *m,
                    const double *orig)
{
    cli_out o;
    dl_err err = {0, ""};
    int rc = cli_out_open(&o, path, &err);
    if (rc != DL_OK)
        return cli_fail(path, &err);
    if (kind == 'j')
        rc = dlj_write_mesh(o.f, m, &err);
    else if (kind == 'v')
        rc = dlj_write_vtu(o.f, m, orig, &err);
    else if (kind == 'n')
        rc = dlj_write_node(o.f, m->xyz, m->np, m->periodic, m->box, &err);
    else
        rc = dlj_write_ele(o.f, m, &err);
    int rc2 = cli_out_close(&o, rc == DL_OK, &err);
    return rc != DL_OK || rc2 != DL_OK ? cli_fail(path, &err) : CLI_OK;
}

static int write_mesh(const char *out, const dl_mesh *m, const double *orig)
{
    if (cli_has_ext(out, ".json"))
        return write_as(out, 'j', m, NULL);
    if (cli_has_ext(out, ".vtu"))
        return write_as(out, 'v', m, orig);
    char *node = cli_sibling(out, ".node"), *ele = cli_sibling(out, ".ele");
    int rc = node == NULL || ele == NULL
           ? cli_error(CLI_FAIL, out, "out of memory")
           : write_as(node, 'n', m, NULL);
    if (rc == CLI_OK)
        rc = write_as(ele, 'e', m, NULL);
    free(node);
    free(ele);
    return rc;
}

/* The original points, which must match the mesh's count. */
static int read_original(const char *path, const dl_mesh *m, dlj_doc *doc)
{
    dl_err err = {0, ""};
    if (cli_read_input(path, doc, &err) != DL_OK)
        return cli_fail(path, &err);
    if (doc->mesh.np != m->np)
        return cli_error(CLI_FAIL, path, "%d points, the mesh has %d",
                         (int)doc->mesh.np, (int)m->np);
    return CLI_OK;
}

int cli_export(int argc, char **argv)
{
    export_args e = {NULL, NULL, NULL};
    int rc = parse(argc, argv, &e);
    if (rc != CLI_OK)
        return rc == CLI_HELP ? CLI_OK : rc;
    dl_mesh m;
    dl_err err = {0, ""};
    int has_tets;
    rc = cli_read_mesh(e.in, &m, &has_tets, &err);
    if (rc == DL_OK && !has_tets)
        rc = dl_err_set(&err, DL_EINPUT, "no tetrahedra: not a mesh");
    if (rc == DL_OK)
        rc = dl_mesh_validate(&m, &err);
    if (rc != DL_OK) {
        dl_mesh_free(&m);
        return cli_fail(e.in, &err);
    }
    dlj_doc orig;
    memset(&orig, 0, sizeof orig);
    rc = e.orig != NULL ? read_original(e.orig, &m, &orig) : CLI_OK;
    if (rc == CLI_OK)
        rc = write_mesh(e.out, &m, e.orig != NULL ? orig.mesh.xyz : NULL);
    dlj_doc_free(&orig);
    dl_mesh_free(&m);
    return rc;
}
