/* files.c: choosing readers and writers by file extension, and output files
 * that appear only when complete (written under a temporary name, then
 * renamed). */
#include "cli.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "nodeele.h"
#include "vtu.h"

int cli_has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), k = strlen(ext);
    return n > k && strcasecmp(path + n - k, ext) == 0;
}

char *cli_sibling(const char *path, const char *ext)
{
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    size_t stem = dot != NULL && (slash == NULL || dot > slash)
                ? (size_t)(dot - path) : strlen(path);
    char *s = malloc(stem + strlen(ext) + 1);
    if (s == NULL)
        return NULL;
    memcpy(s, path, stem);
    strcpy(s + stem, ext);
    return s;
}

int cli_read_input(const char *path, dlj_doc *doc, dl_err *err)
{
    int base, rc;
    memset(doc, 0, sizeof *doc);
    if (cli_has_ext(path, ".vtu") || cli_has_ext(path, ".ele"))
        rc = cli_read_mesh(path, &doc->mesh, &doc->has_tets, err);
    else if (cli_has_ext(path, ".node"))
        rc = dlj_read_node_file(path, &doc->mesh, &base, err);
    else
        return dlj_read_json_file(path, doc, err);
    if (rc != DL_OK)
        return rc;
    dl_options_default(&doc->opt);
    doc->opt.periodic = doc->mesh.periodic;
    memcpy(doc->opt.box, doc->mesh.box, sizeof doc->opt.box);
    return DL_OK;
}

/* A .node/.ele pair named by either file; errors name the file. */
static int read_pair(const char *path, dl_mesh *m, dl_err *err)
{
    char *node = cli_sibling(path, ".node"), *ele = cli_sibling(path, ".ele");
    int base = 0, rc;
    dl_err e = {0, ""};
    memset(m, 0, sizeof *m);
    if (node == NULL || ele == NULL)
        rc = dl_err_set(err, DL_ENOMEM, "out of memory");
    else if ((rc = dlj_read_node_file(node, m, &base, &e)) != DL_OK)
        dl_err_set(err, rc, "%s: %s", node, e.msg);
    else if ((rc = dlj_read_ele_file(ele, base, m, &e)) != DL_OK)
        dl_err_set(err, rc, "%s: %s", ele, e.msg);
    if (rc != DL_OK)
        dl_mesh_free(m);
    free(node);
    free(ele);
    return rc;
}

int cli_read_mesh(const char *path, dl_mesh *m, int *has_tets, dl_err *err)
{
    memset(m, 0, sizeof *m);
    *has_tets = 1;
    if (cli_has_ext(path, ".vtu"))
        return dlj_read_vtu_file(path, m, err);
    if (cli_has_ext(path, ".node") || cli_has_ext(path, ".ele"))
        return read_pair(path, m, err);
    dlj_doc doc;
    int rc = dlj_read_json_file(path, &doc, err);
    if (rc != DL_OK)
        return rc;
    *m = doc.mesh;
    *has_tets = doc.has_tets;
    return DL_OK;
}

int cli_out_open(cli_out *o, const char *path, dl_err *err)
{
    memset(o, 0, sizeof *o);
    if (strcmp(path, "-") == 0) {
        o->f = stdout;
        return DL_OK;
    }
    size_t n = strlen(path) + 32;
    o->path = malloc(strlen(path) + 1);
    o->tmp = malloc(n);
    if (o->path == NULL || o->tmp == NULL) {
        free(o->path);
        free(o->tmp);
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    }
    strcpy(o->path, path);
    snprintf(o->tmp, n, "%s.tmp.%ld", path, (long)getpid());
    o->f = fopen(o->tmp, "wb");
    if (o->f == NULL) {
        int rc = dl_err_set(err, DL_EIO, "cannot create: %s",
                            strerror(errno));
        free(o->path);
        free(o->tmp);
        memset(o, 0, sizeof *o);
        return rc;
    }
    return DL_OK;
}

int cli_out_close(cli_out *o, int ok, dl_err *err)
{
    int rc = DL_OK;
    if (o->f == NULL)
        return DL_OK;
    if (o->tmp == NULL) {
        if (fflush(o->f) != 0 && ok)
            rc = dl_err_set(err, DL_EIO, "write failed: %s",
                            strerror(errno));
    } else {
        if (fclose(o->f) != 0 && ok)
            rc = dl_err_set(err, DL_EIO, "write failed: %s",
                            strerror(errno));
        if (ok && rc == DL_OK && rename(o->tmp, o->path) != 0)
            rc = dl_err_set(err, DL_EIO, "cannot rename into place: %s",
                            strerror(errno));
        if (!ok || rc != DL_OK)
            unlink(o->tmp);
    }
    free(o->path);
    free(o->tmp);
    memset(o, 0, sizeof *o);
    return rc;
}
