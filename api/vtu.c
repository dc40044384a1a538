/* vtu.c: VTK XML UnstructuredGrid writing and reading; see vtu.h.
 * The reader is a small tag scanner, not a general XML parser: it follows
 * the element nesting (VTKFile > UnstructuredGrid > Piece > Points, Cells,
 * PointData, CellData; FieldData), reads the ASCII DataArrays it needs and
 * skips the others. */
#include "vtu.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fileio.h"
#include "quality.h"

#define ZERO_CODE 13   /* offset (0,0,0) as (ox+1)*9 + (oy+1)*3 + (oz+1) */
#define MAX_DEPTH 16

/* ---- writing ----------------------------------------------------------- */

static int offset_code(const int8_t *o)
{
    return (o[0] + 1) * 9 + (o[1] + 1) * 3 + (o[2] + 1);
}

static void code_offset(int code, int o[3])
{
    o[0] = code / 9 - 1;
    o[1] = code / 3 % 3 - 1;
    o[2] = code % 3 - 1;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The extra vertices of a periodic mesh: sorted unique keys
 * point * 27 + offset code, one per (point, non-zero offset) pair used. */
static int extra_vertices(const dl_mesh *m, int64_t **keys, int64_t *nk)
{
    *nk = 0;
    *keys = NULL;
    if (!m->periodic || m->offset == NULL || m->nt == 0)
        return DL_OK;
    int64_t *k = malloc(4 * (size_t)m->nt * sizeof *k), n = 0;
    if (k == NULL)
        return DL_ENOMEM;
    for (int64_t c = 0; c < 4 * (int64_t)m->nt; c++) {
        int code = offset_code(m->offset + 3 * c);
        if (code != ZERO_CODE)
            k[n++] = (int64_t)m->tet[c] * 27 + code;
    }
    qsort(k, (size_t)n, sizeof *k, cmp_i64);
    int64_t u = 0;
    for (int64_t j = 0; j < n; j++)
        if (u == 0 || k[j] != k[u - 1])
            k[u++] = k[j];
    *keys = k;
    *nk = u;
    return DL_OK;
}

/* Vertex number of corner c (= 4t + k) of the mesh. */
static int64_t vertex_of(const dl_mesh *m, const int64_t *keys, int64_t nk,
                         int64_t c)
{
    if (!m->periodic || m->offset == NULL)
        return m->tet[c];
    int code = offset_code(m->offset + 3 * c);
    if (code == ZERO_CODE)
        return m->tet[c];
    int64_t key = (int64_t)m->tet[c] * 27 + code;
    const int64_t *hit = bsearch(&key, keys, (size_t)nk, sizeof key,
                                 cmp_i64);
    return m->np + (hit - keys);
}

/* Point and offset of vertex v. */
static void vertex_source(const dl_mesh *m, const int64_t *keys, int64_t v,
                          int32_t *p, int o[3])
{
    if (v < m->np) {
        *p = (int32_t)v;
        o[0] = o[1] = o[2] = 0;
        return;
    }
    int64_t key = keys[v - m->np];
    *p = (int32_t)(key / 27);
    code_offset((int)(key % 27), o);
}

static void open_array(FILE *f, const char *type, const char *name, int nc)
{
    fprintf(f, "        <DataArray type=\"%s\"", type);
    if (name != NULL)
        fprintf(f, " Name=\"%s\"", name);
    fprintf(f, " NumberOfComponents=\"%d\" format=\"ascii\">\n", nc);
}

static void close_array(FILE *f)
{
    fputs("        </DataArray>\n", f);
}

static void put_point_data(FILE *f, const dl_mesh *m, const double *orig,
                           const int64_t *keys, int64_t nv)
{
    int per = m->periodic && m->offset != NULL;
    if (orig == NULL && !per)
        return;
    fputs(orig ? "      <PointData Vectors=\"displacement\">\n"
               : "      <PointData>\n", f);
    int32_t p;
    int o[3];
    if (orig != NULL) {
        open_array(f, "Float64", "displacement", 3);
        for (int64_t v = 0; v < nv; v++) {
            vertex_source(m, keys, v, &p, o);
            const double *a = m->xyz + 3 * (int64_t)p;
            const double *b = orig + 3 * (int64_t)p;
            fprintf(f, "          %.17g %.17g %.17g\n", a[0] - b[0],
                    a[1] - b[1], a[2] - b[2]);
        }
        close_array(f);
    }
    if (per) {
        open_array(f, "Int32", "desliver_point", 1);
        for (int64_t v = 0; v < nv; v++) {
            vertex_source(m, keys, v, &p, o);
            fprintf(f, "          %d\n", (int)p);
        }
        close_array(f);
        open_array(f, "Int32", "desliver_offset", 3);
        for (int64_t v = 0; v < nv; v++) {
            vertex_source(m, keys, v, &p, o);
            fprintf(f, "          %d %d %d\n", o[0], o[1], o[2]);
        }
        close_array(f);
    }
    fputs("      </PointData>\n", f);
}

static void put_cell_data(FILE *f, const dl_mesh *m)
{
    fputs("      <CellData Scalars=\"min_dihedral\">\n", f);
    for (int pass = 0; pass < 2; pass++) {
        open_array(f, "Float64", pass ? "sigma_normalized" : "min_dihedral",
                   1);
        for (int32_t t = 0; t < m->nt; t++) {
            double p[4][3];
            dl_tetq q;
            for (int k = 0; k < 4; k++)
                dl_mesh_vertex(m, t, k, p[k]);
            dl_tet_quality(p[0], p[1], p[2], p[3], &q);
            fprintf(f, "          %.17g\n", pass ? q.sigma_norm
                                                 : q.min_dihedral);
        }
        close_array(f);
    }
    fputs("      </CellData>\n", f);
}

static void put_points(FILE *f, const dl_mesh *m, const int64_t *keys,
                       int64_t nv)
{
    fputs("      <Points>\n", f);
    open_array(f, "Float64", NULL, 3);
    for (int64_t v = 0; v < nv; v++) {
        int32_t p;
        int o[3];
        vertex_source(m, keys, v, &p, o);
        const double *x = m->xyz + 3 * (int64_t)p;
        double y[3];
        for (int j = 0; j < 3; j++)  /* as dl_mesh_vertex computes it */
            y[j] = x[j] + (double)o[j] * m->box[j];
        if (v < m->np)
            memcpy(y, x, sizeof y);
        fprintf(f, "          %.17g %.17g %.17g\n", y[0], y[1], y[2]);
    }
    close_array(f);
    fputs("      </Points>\n", f);
}

static void put_cells(FILE *f, const dl_mesh *m, const int64_t *keys,
                      int64_t nk)
{
    fputs("      <Cells>\n", f);
    open_array(f, "Int64", "connectivity", 1);
    for (int64_t t = 0; t < m->nt; t++)
        fprintf(f, "          %lld %lld %lld %lld\n",
                (long long)vertex_of(m, keys, nk, 4 * t),
                (long long)vertex_of(m, keys, nk, 4 * t + 1),
                (long long)vertex_of(m, keys, nk, 4 * t + 2),
                (long long)vertex_of(m, keys, nk, 4 * t + 3));
    close_array(f);
    open_array(f, "Int64", "offsets", 1);
    for (int64_t t = 0; t < m->nt; t++)
        fprintf(f, "          %lld\n", (long long)(4 * (t + 1)));
    close_array(f);
    open_array(f, "UInt8", "types", 1);
    for (int64_t t = 0; t < m->nt; t++)
        fputs("          10\n", f);
    close_array(f);
    fputs("      </Cells>\n", f);
}

int dlj_write_vtu(FILE *f, const dl_mesh *m, const double *orig,
                  dl_err *err)
{
    int64_t *keys, nk;
    if (extra_vertices(m, &keys, &nk) != DL_OK)
        return dl_err_set(err, DL_ENOMEM, "out of memory writing .vtu");
    int64_t nv = m->np + nk;
    int per = m->periodic && m->offset != NULL;
    fprintf(f, "<?xml version=\"1.0\"?>\n<!-- desliver: %d points, %d "
            "tetrahedra%s -->\n", (int)m->np, (int)m->nt,
            per ? "; periodic, written unwrapped: vertex v < n_points is "
                  "point v, the others are copies point + offset * box "
                  "(PointData desliver_point, desliver_offset; FieldData "
                  "desliver_box)" : "");
    fputs("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
          "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
          "  <UnstructuredGrid>\n", f);
    if (per) {
        fputs("    <FieldData>\n", f);
        fprintf(f, "        <DataArray type=\"Float64\" Name=\"desliver_box\""
                " NumberOfTuples=\"1\" NumberOfComponents=\"3\" "
                "format=\"ascii\">\n          %.17g %.17g %.17g\n",
                m->box[0], m->box[1], m->box[2]);
        close_array(f);
        fputs("    </FieldData>\n", f);
    }
    fprintf(f, "    <Piece NumberOfPoints=\"%lld\" NumberOfCells=\"%d\">\n",
            (long long)nv, (int)m->nt);
    put_point_data(f, m, orig, keys, nv);
    put_cell_data(f, m);
    put_points(f, m, keys, nv);
    put_cells(f, m, keys, nk);
    fputs("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n", f);
    free(keys);
    return dlj_check_write(f, err);
}

/* ---- reading ----------------------------------------------------------- */

typedef struct darray {
    double *v;        /* values, in file order */
    size_t n, cap;
    int present;
} darray;

enum { A_POINTS, A_CONN, A_OFFS, A_TYPES, A_DPOINT, A_DOFFSET, A_DBOX,
       N_ARRAYS };

typedef struct xml {
    const char *s;
    size_t n, i;
    dl_err *err;
    char stack[MAX_DEPTH][24]; /* names of the open elements */
    int depth;
    long long np, nc;          /* from <Piece> */
    int pieces, root;
    darray a[N_ARRAYS];
} xml;

static int line_at(const xml *x, size_t pos)
{
    int line = 1;
    for (size_t j = 0; j < pos && j < x->n; j++)
        line += x->s[j] == '\n';
    return line;
}

static int fail(const xml *x, size_t pos, const char *what)
{
    return dl_err_set(x->err, DL_EINPUT, "line %d: %s", line_at(x, pos),
                      what);
}

/* Position of needle at or after from, or n. */
static size_t find(const xml *x, size_t from, const char *needle)
{
    size_t k = strlen(needle);
    for (size_t j = from; j + k <= x->n; j++)
        if (x->s[j] == needle[0] && memcmp(x->s + j, needle, k) == 0)
            return j;
    return x->n;
}

/* The value of attribute name in the tag text s[0..len), into out. */
static int attr(const char *s, size_t len, const char *name, char *out,
                size_t cap)
{
    size_t k = strlen(name);
    for (size_t j = 0; j + k + 2 < len; j++) {
        char q = s[j + k + 1];
        if (memcmp(s + j, name, k) != 0 || s[j + k] != '='
            || (q != '"' && q != '\'') || (j > 0 && s[j - 1] != ' '
                                           && s[j - 1] != '\t'
                                           && s[j - 1] != '\n'
                                           && s[j - 1] != '\r'))
            continue;
        size_t a = j + k + 2, b = a;
        while (b < len && s[b] != q)
            b++;
        size_t m = b - a < cap - 1 ? b - a : cap - 1;
        memcpy(out, s + a, m);
        out[m] = '\0';
        return 1;
    }
    return 0;
}

static int attr_count(const xml *x, size_t pos, const char *tag, size_t len,
                      const char *name, long long *v)
{
    char buf[32], *end;
    if (!attr(tag, len, name, buf, sizeof buf))
        return fail(x, pos, "<Piece> lacks NumberOfPoints or NumberOfCells");
    *v = strtoll(buf, &end, 10);
    if (end == buf || *end != '\0' || *v < 0 || *v >= (1LL << 29))
        return dl_err_set(x->err, DL_EINPUT, "line %d: %s=\"%s\": not a "
                          "count in [0, 2^29)", line_at(x, pos), name, buf);
    return DL_OK;
}

/* Which of our arrays a DataArray named name under parent is, or -1. */
static int array_slot(const char *parent, const char *name)
{
    if (strcmp(parent, "Points") == 0)
        return A_POINTS;
    if (strcmp(parent, "Cells") == 0)
        return strcmp(name, "connectivity") == 0 ? A_CONN
             : strcmp(name, "offsets") == 0 ? A_OFFS
             : strcmp(name, "types") == 0 ? A_TYPES : -1;
    if (strcmp(parent, "PointData") == 0)
        return strcmp(name, "desliver_point") == 0 ? A_DPOINT
             : strcmp(name, "desliver_offset") == 0 ? A_DOFFSET : -1;
    if (strcmp(parent, "FieldData") == 0 && strcmp(name, "desliver_box") == 0)
        return A_DBOX;
    return -1;
}

static int push_value(darray *d, double v)
{
    if (d->n == d->cap) {
        size_t cap = d->cap ? 2 * d->cap : 1024;
        double *p = realloc(d->v, cap * sizeof *p);
        if (p == NULL)
            return DL_ENOMEM;
        d->v = p;
        d->cap = cap;
    }
    d->v[d->n++] = v;
    return DL_OK;
}

/* The numbers of s[from..to), which ends at '<', so strtod stops there. */
static int numbers(xml *x, size_t from, size_t to, const char *name,
                   darray *d)
{
    size_t j = from;
    for (;;) {
        while (j < to && (x->s[j] == ' ' || x->s[j] == '\n'
                          || x->s[j] == '\t' || x->s[j] == '\r'))
            j++;
        if (j >= to)
            return DL_OK;
        char *end;
        double v = strtod(x->s + j, &end);
        size_t e = (size_t)(end - x->s);
        if (e == j || e > to || (e < to && x->s[e] != ' '
                                 && x->s[e] != '\n' && x->s[e] != '\t'
                                 && x->s[e] != '\r'))
            return dl_err_set(x->err, DL_EINPUT, "line %d: DataArray %s: "
                              "not a number", line_at(x, j), name);
        if (!isfinite(v))
            return dl_err_set(x->err, DL_EINPUT, "line %d: DataArray %s: "
                              "not a finite number", line_at(x, j), name);
        if (push_value(d, v) != DL_OK)
            return dl_err_set(x->err, DL_ENOMEM, "out of memory");
        j = e;
    }
}

/* A <DataArray> whose tag is s[pos..pos+len); x->i is past the tag. */
static int data_array(xml *x, size_t pos, const char *tag, size_t len,
                      int closed)
{
    char name[64] = "", format[32] = "ascii";
    attr(tag, len, "Name", name, sizeof name);
    attr(tag, len, "format", format, sizeof format);
    const char *parent = x->depth > 0 ? x->stack[x->depth - 1] : "";
    int slot = array_slot(parent, name);
    if (slot >= 0 && strcmp(format, "ascii") != 0)
        return dl_err_set(x->err, DL_EINPUT, "line %d: DataArray %s has "
                          "format=\"%s\": only ascii is supported",
                          line_at(x, pos), name[0] ? name : parent, format);
    if (closed) {
        if (slot >= 0)
            x->a[slot].present = 1;
        return DL_OK;
    }
    size_t end = find(x, x->i, "</DataArray");
    if (end == x->n)
        return fail(x, pos, "<DataArray> is not closed");
    int rc = DL_OK;
    if (slot >= 0) {
        if (x->a[slot].present)
            return dl_err_set(x->err, DL_EINPUT, "line %d: DataArray %s "
                              "given twice", line_at(x, pos),
                              name[0] ? name : parent);
        x->a[slot].present = 1;
        rc = numbers(x, x->i, end, name[0] ? name : parent, &x->a[slot]);
    }
    size_t gt = end;   /* past the closing tag, which is not stacked */
    while (gt < x->n && x->s[gt] != '>')
        gt++;
    x->i = gt < x->n ? gt + 1 : gt;
    return rc;
}

/* An opening tag s[pos..pos+len) with the given name. */
static int open_tag(xml *x, size_t pos, const char *tag, size_t len,
                    const char *name, int closed)
{
    char type[40];
    if (strcmp(name, "DataArray") == 0)
        return data_array(x, pos, tag, len, closed);
    if (strcmp(name, "VTKFile") == 0) {
        if (!attr(tag, len, "type", type, sizeof type)
            || strcmp(type, "UnstructuredGrid") != 0)
            return fail(x, pos, "not a VTK UnstructuredGrid file");
        x->root = 1;
    }
    if (strcmp(name, "Piece") == 0) {
        if (++x->pieces > 1)
            return fail(x, pos, "more than one <Piece> is not supported");
        int rc = attr_count(x, pos, tag, len, "NumberOfPoints", &x->np);
        if (rc == DL_OK)
            rc = attr_count(x, pos, tag, len, "NumberOfCells", &x->nc);
        if (rc != DL_OK)
            return rc;
    }
    if (closed)
        return DL_OK;
    if (x->depth == MAX_DEPTH)
        return fail(x, pos, "elements nested too deeply");
    snprintf(x->stack[x->depth++], sizeof x->stack[0], "%s", name);
    return DL_OK;
}

static int starts(const xml *x, size_t pos, const char *prefix)
{
    size_t k = strlen(prefix);
    return pos + k <= x->n && memcmp(x->s + pos, prefix, k) == 0;
}

/* The tag at x->i (which holds '<'). */
static int tag(xml *x)
{
    size_t pos = x->i;
    const char *skip = starts(x, pos, "<?") ? "?>"
                     : starts(x, pos, "<!--") ? "-->"
                     : starts(x, pos, "<!") ? ">" : NULL;
    if (skip != NULL) {
        size_t e = find(x, pos + 2, skip);
        if (e == x->n)
            return fail(x, pos, "unterminated markup");
        x->i = e + strlen(skip);
        return DL_OK;
    }
    size_t e = pos + 1;
    char q = 0;
    while (e < x->n && (q || x->s[e] != '>')) {
        if (x->s[e] == '"' || x->s[e] == '\'')
            q = q == x->s[e] ? 0 : q ? q : x->s[e];
        e++;
    }
    if (e == x->n)
        return fail(x, pos, "unterminated tag");
    x->i = e + 1;
    int closing = x->s[pos + 1] == '/', closed = x->s[e - 1] == '/';
    size_t a = pos + 1 + (size_t)closing, b = a;
    while (b < e && x->s[b] != ' ' && x->s[b] != '\t' && x->s[b] != '\n'
           && x->s[b] != '\r' && x->s[b] != '/')
        b++;
    char name[24];
    snprintf(name, sizeof name, "%.*s", (int)(b - a), x->s + a);
    if (!closing)
        return open_tag(x, pos, x->s + pos, e - pos, name, closed);
    if (x->depth == 0 || strcmp(x->stack[x->depth - 1], name) != 0)
        return fail(x, pos, "closing tag does not match the open element");
    x->depth--;
    return DL_OK;
}

static int scan_tags(xml *x)
{
    for (;;) {
        while (x->i < x->n && x->s[x->i] != '<')
            x->i++;
        if (x->i + 1 >= x->n)
            break;
        int rc = tag(x);
        if (rc != DL_OK)
            return rc;
    }
    if (!x->root)
        return fail(x, x->n, "no <VTKFile type=\"UnstructuredGrid\"> element");
    if (x->pieces == 0)
        return fail(x, x->n, "no <Piece> element");
    if (!x->a[A_POINTS].present || !x->a[A_CONN].present
        || !x->a[A_OFFS].present || !x->a[A_TYPES].present)
        return fail(x, x->n, "missing Points or Cells arrays "
                    "(connectivity, offsets, types)");
    return DL_OK;
}

/* Array sizes against the <Piece> counts, and the cells: tets only. */
static int check_cells(const xml *x)
{
    const darray *a = x->a;
    if (a[A_POINTS].n != 3 * (size_t)x->np)
        return dl_err_set(x->err, DL_EINPUT, "Points has %zu values, "
                          "expected 3 * NumberOfPoints = %lld",
                          a[A_POINTS].n, 3 * x->np);
    if (a[A_TYPES].n != (size_t)x->nc || a[A_OFFS].n != (size_t)x->nc
        || a[A_CONN].n != 4 * (size_t)x->nc)
        return dl_err_set(x->err, DL_EINPUT, "Cells arrays have %zu types, "
                          "%zu offsets, %zu connectivity values; expected "
                          "%lld, %lld, %lld (tetrahedra only)",
                          a[A_TYPES].n, a[A_OFFS].n, a[A_CONN].n, x->nc,
                          x->nc, 4 * x->nc);
    for (long long c = 0; c < x->nc; c++) {
        if (a[A_TYPES].v[c] != 10)
            return dl_err_set(x->err, DL_EINPUT, "cell %lld: type %.17g, "
                              "only tetrahedra (10) are supported", c,
                              a[A_TYPES].v[c]);
        if (a[A_OFFS].v[c] != 4.0 * (double)(c + 1))
            return dl_err_set(x->err, DL_EINPUT, "cell %lld: offset %.17g, "
                              "expected %lld (4 vertices per cell)", c,
                              a[A_OFFS].v[c], 4 * (c + 1));
    }
    for (size_t j = 0; j < a[A_CONN].n; j++) {
        double v = a[A_CONN].v[j];
        if (v != floor(v) || v < 0 || v >= (double)x->np)
            return dl_err_set(x->err, DL_EINPUT, "cell %zu: vertex %.17g: "
                              "not an index in [0, %lld)", j / 4, v, x->np);
    }
    return DL_OK;
}

/* Whether the desliver periodic arrays are there; then they must be
 * consistent: vertices 0..n-1 are the points, the rest offset copies. */
static int periodic_points(const xml *x, int32_t *np)
{
    const darray *a = x->a;
    if (!a[A_DBOX].present)
        return 0;
    if (a[A_DBOX].n != 3 || a[A_DPOINT].n != (size_t)x->np
        || a[A_DOFFSET].n != 3 * (size_t)x->np)
        return dl_err_set(x->err, DL_EINPUT, "desliver_box, desliver_point "
                          "and desliver_offset do not fit NumberOfPoints");
    for (int j = 0; j < 3; j++)
        if (!(a[A_DBOX].v[j] > 0))
            return dl_err_set(x->err, DL_EINPUT, "desliver_box[%d] = %.17g: "
                              "must be positive", j, a[A_DBOX].v[j]);
    long long n = 0;
    while (n < x->np && a[A_DOFFSET].v[3 * n] == 0
           && a[A_DOFFSET].v[3 * n + 1] == 0 && a[A_DOFFSET].v[3 * n + 2] == 0)
        n++;
    for (long long v = 0; v < x->np; v++) {
        double p = a[A_DPOINT].v[v];
        int ok = v < n ? p == (double)v : p == floor(p) && p >= 0 && p < n;
        for (int j = 0; j < 3 && ok; j++) {
            double o = a[A_DOFFSET].v[3 * v + j];
            ok = o == -1 || o == 0 || o == 1;
        }
        if (!ok || (v >= n && a[A_DOFFSET].v[3 * v] == 0
                    && a[A_DOFFSET].v[3 * v + 1] == 0
                    && a[A_DOFFSET].v[3 * v + 2] == 0))
            return dl_err_set(x->err, DL_EINPUT, "vertex %lld: inconsistent "
                              "desliver_point / desliver_offset", v);
    }
    *np = (int32_t)n;
    return 1;
}

static int build_mesh(const xml *x, dl_mesh *m)
{
    const darray *a = x->a;
    int32_t np = (int32_t)x->np;
    int per = periodic_points(x, &np);
    if (per < 0)
        return per;
    m->np = np;
    m->nt = (int32_t)x->nc;
    m->periodic = per;
    m->box[0] = m->box[1] = m->box[2] = 1.0;
    m->xyz = malloc(3 * (size_t)(np ? np : 1) * sizeof(double));
    m->tet = malloc(4 * (size_t)(m->nt ? m->nt : 1) * sizeof(int32_t));
    m->offset = per ? malloc(12 * (size_t)(m->nt ? m->nt : 1)) : NULL;
    if (m->xyz == NULL || m->tet == NULL || (per && m->offset == NULL))
        return dl_err_set(x->err, DL_ENOMEM, "out of memory");
    memcpy(m->xyz, a[A_POINTS].v, 3 * (size_t)np * sizeof(double));
    if (per)
        memcpy(m->box, a[A_DBOX].v, sizeof m->box);
    for (size_t c = 0; c < 4 * (size_t)m->nt; c++) {
        size_t v = (size_t)a[A_CONN].v[c];
        m->tet[c] = per ? (int32_t)a[A_DPOINT].v[v] : (int32_t)v;
        for (int j = 0; per && j < 3; j++)
            m->offset[3 * c + j] = (int8_t)a[A_DOFFSET].v[3 * v + j];
    }
    return DL_OK;
}

int dlj_parse_vtu(const char *text, size_t len, dl_mesh *m, dl_err *err)
{
    memset(m, 0, sizeof *m);
    xml *x = calloc(1, sizeof *x);
    if (x == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory");
    x->s = text;
    x->n = len;
    x->err = err;
    int rc = scan_tags(x);
    if (rc == DL_OK)
        rc = check_cells(x);
    if (rc == DL_OK)
        rc = build_mesh(x, m);
    for (int k = 0; k < N_ARRAYS; k++)
        free(x->a[k].v);
    free(x);
    if (rc != DL_OK)
        dl_mesh_free(m);
    return rc;
}

int dlj_read_vtu_file(const char *path, dl_mesh *m, dl_err *err)
{
    char *buf;
    size_t len;
    memset(m, 0, sizeof *m);
    int rc = dlj_read_all(path, &buf, &len, err);
    if (rc != DL_OK)
        return rc;
    rc = dlj_parse_vtu(buf, len, m, err);
    free(buf);
    return rc;
}
