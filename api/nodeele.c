/* nodeele.c: TetGen .node/.ele reading and writing; see nodeele.h.
 * The reader walks the text line by line (numbers converted with strtod /
 * strtoll on NUL-terminated copies of each token), so messages can name
 * the line. */
#include "nodeele.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fileio.h"

#define MAX_TOK 32          /* tokens kept per line; more are only counted */
#define TOK_CAP 128         /* longer tokens are not numbers we accept */
#define MAX_ITEMS (1 << 29) /* keeps 4*n+3 in int32 */
#define MARK "desliver periodic box"

typedef struct tok {
    const char *p;
    size_t len;
} tok;

typedef struct lines {
    const char *s;
    size_t n, i;
    int line;          /* 1-based number of the line last read */
    dl_err *err;
    int periodic;      /* the desliver periodic comment was seen */
    double box[3];
    int bad_mark;      /* the comment was there but unreadable */
} lines;

/* Makes room for item k (esize bytes each) of an array of n announced
 * items: the header's count is not trusted for one big allocation, the
 * array grows with the lines actually read. */
static int reserve(void **p, size_t *cap, int64_t k, int64_t n, size_t esize)
{
    if ((size_t)k < *cap)
        return DL_OK;
    size_t c = *cap ? 2 * *cap : 4096;
    if (c > (size_t)n)
        c = (size_t)n;
    void *q = realloc(*p, c * esize);
    if (q == NULL)
        return DL_ENOMEM;
    *p = q;
    *cap = c;
    return DL_OK;
}

/* A comment: looks for desliver's periodic marker. */
static void comment(lines *L, const char *c, size_t len)
{
    char buf[160];
    size_t k = len < sizeof buf - 1 ? len : sizeof buf - 1;
    memcpy(buf, c, k);
    buf[k] = '\0';
    const char *m = strstr(buf, MARK);
    if (m == NULL)
        return;
    double b[3];
    char *end;
    const char *q = m + strlen(MARK);
    for (int j = 0; j < 3; j++) {
        b[j] = strtod(q, &end);
        if (end == q || !isfinite(b[j]) || b[j] <= 0) {
            L->bad_mark = L->line;
            return;
        }
        q = end;
    }
    L->periodic = 1;
    memcpy(L->box, b, sizeof b);
}

/* The next line holding data: its tokens (at most MAX_TOK kept, *ntok all
 * of them). Returns 0 at the end of the text. */
static int next_line(lines *L, tok *t, int *ntok)
{
    while (L->i < L->n) {
        size_t start = L->i, end = start;
        while (end < L->n && L->s[end] != '\n')
            end++;
        L->i = end < L->n ? end + 1 : end;
        L->line++;
        int nt = 0;
        for (size_t j = start; j < end;) {
            char c = L->s[j];
            if (c == '#') {
                comment(L, L->s + j, end - j);
                break;
            }
            if (c == ' ' || c == '\t' || c == '\r' || c == ',') {
                j++;
                continue;
            }
            size_t k = j;
            while (k < end && L->s[k] != ' ' && L->s[k] != '\t'
                   && L->s[k] != '\r' && L->s[k] != ',' && L->s[k] != '#')
                k++;
            if (nt < MAX_TOK)
                t[nt] = (tok){L->s + j, k - j};
            nt++;
            j = k;
        }
        if (nt > 0) {
            *ntok = nt;
            return 1;
        }
    }
    return 0;
}

/* The token as printable text (cut, control characters replaced). */
static void show(const tok *t, char *out, size_t cap)
{
    size_t k = t->len < cap - 4 ? t->len : cap - 4;
    for (size_t j = 0; j < k; j++) {
        unsigned char c = (unsigned char)t->p[j];
        out[j] = c < 0x20 || c == 0x7f ? '?' : (char)c;
    }
    strcpy(out + k, t->len > k ? "..." : "");
}

static int tok_double(lines *L, const tok *t, const char *what, double *v)
{
    char buf[TOK_CAP], e[40];
    char *end = buf;
    if (t->len < sizeof buf) {
        memcpy(buf, t->p, t->len);
        buf[t->len] = '\0';
        *v = strtod(buf, &end);
    }
    show(t, e, sizeof e);
    if (t->len >= sizeof buf || end == buf || *end != '\0')
        return dl_err_set(L->err, DL_EINPUT, "line %d: %s = %s: not a number",
                          L->line, what, e);
    if (!isfinite(*v))
        return dl_err_set(L->err, DL_EINPUT,
                          "line %d: %s = %s: not a finite number", L->line,
                          what, e);
    return DL_OK;
}

static int tok_int(lines *L, const tok *t, const char *what, long long lo,
                   long long hi, long long *v)
{
    char buf[TOK_CAP], e[40];
    char *end = buf;
    errno = 0;
    if (t->len < sizeof buf) {
        memcpy(buf, t->p, t->len);
        buf[t->len] = '\0';
        *v = strtoll(buf, &end, 10);
    }
    show(t, e, sizeof e);
    if (t->len >= sizeof buf || end == buf || *end != '\0' || errno != 0)
        return dl_err_set(L->err, DL_EINPUT,
                          "line %d: %s = %s: not an integer", L->line, what,
                          e);
    if (*v < lo || *v > hi)
        return dl_err_set(L->err, DL_EINPUT,
                          "line %d: %s = %s: must be in [%lld, %lld]",
                          L->line, what, e, lo, hi);
    return DL_OK;
}

/* The header line: count, then the given fields, each within its range. */
static int header(lines *L, const char *file, int nfield,
                  const char *const *names, const long long (*range)[2],
                  long long *vals)
{
    tok t[MAX_TOK];
    int nt;
    if (!next_line(L, t, &nt))
        return dl_err_set(L->err, DL_EINPUT, "empty %s file (expected a "
                          "header line)", file);
    if (nt < 1 || nt > nfield)
        return dl_err_set(L->err, DL_EINPUT, "line %d: %s header has %d "
                          "numbers, expected 1 to %d", L->line, file, nt,
                          nfield);
    for (int k = 0; k < nt; k++) {
        int rc = tok_int(L, &t[k], names[k], range[k][0], range[k][1],
                         &vals[k]);
        if (rc != DL_OK)
            return rc;
    }
    return DL_OK;
}

/* The index at the start of data line k: the base, then consecutive. */
static int line_index(lines *L, const tok *t, const char *what, int64_t k,
                      int *base)
{
    long long idx;
    int rc = tok_int(L, t, what, 0, INT32_MAX, &idx);
    if (rc != DL_OK)
        return rc;
    if (k == 0) {
        if (idx > 1)
            return dl_err_set(L->err, DL_EINPUT, "line %d: first %s is %lld, "
                              "expected 0 or 1", L->line, what, idx);
        *base = (int)idx;
    } else if (idx != *base + k) {
        return dl_err_set(L->err, DL_EINPUT, "line %d: %s %lld, expected "
                          "%lld", L->line, what, idx, (long long)(*base + k));
    }
    return DL_OK;
}

/* No data may follow the announced lines. */
static int no_more(lines *L, const char *what, int64_t n)
{
    tok t[MAX_TOK];
    int nt;
    if (next_line(L, t, &nt))
        return dl_err_set(L->err, DL_EINPUT, "line %d: unexpected data after "
                          "the %lld %s", L->line, (long long)n, what);
    return DL_OK;
}

static int node_points(lines *L, dl_mesh *m, int extra, int *base)
{
    tok t[MAX_TOK];
    int nt, rc;
    static const char *const axis[3] = {"x", "y", "z"};
    size_t cap = 0;
    for (int64_t k = 0; k < m->np; k++) {
        if (reserve((void **)&m->xyz, &cap, k, m->np, 3 * sizeof(double)))
            return dl_err_set(L->err, DL_ENOMEM, "out of memory");
        if (!next_line(L, t, &nt))
            return dl_err_set(L->err, DL_EINPUT, "line %d: end of file after "
                              "%lld of %d points", L->line, (long long)k,
                              (int)m->np);
        if (nt < 4 || nt > 4 + extra)
            return dl_err_set(L->err, DL_EINPUT, "line %d: %d numbers, "
                              "expected %d to %d (index, x, y, z, "
                              "attributes, marker)", L->line, nt, 4,
                              4 + extra);
        if ((rc = line_index(L, &t[0], "point index", k, base)) != DL_OK)
            return rc;
        for (int j = 0; j < 3; j++)
            if ((rc = tok_double(L, &t[1 + j], axis[j],
                                 &m->xyz[3 * k + j])) != DL_OK)
                return rc;
    }
    return no_more(L, "points", m->np);
}

int dlj_parse_node(const char *text, size_t len, dl_mesh *m, int *base,
                   dl_err *err)
{
    static const char *const names[4] = {"number of points", "dimension",
                                         "number of attributes",
                                         "boundary markers"};
    static const long long range[4][2] = {{0, MAX_ITEMS}, {3, 3},
                                          {0, 1000000}, {0, 1}};
    lines L = {text, len, 0, 0, err, 0, {1, 1, 1}, 0};
    long long h[4] = {0, 3, 0, 0};
    memset(m, 0, sizeof *m);
    *base = 0;
    int rc = header(&L, ".node", 4, names, range, h);
    if (rc != DL_OK)
        return rc;
    m->np = (int32_t)h[0];
    rc = node_points(&L, m, (int)(h[2] + h[3]), base);
    if (rc == DL_OK && L.bad_mark)
        rc = dl_err_set(err, DL_EINPUT, "line %d: unreadable '" MARK "' "
                        "comment (expected 3 positive numbers)", L.bad_mark);
    if (rc != DL_OK) {
        dl_mesh_free(m);
        memset(m, 0, sizeof *m);
        return rc;
    }
    m->periodic = L.periodic;
    memcpy(m->box, L.box, sizeof m->box);
    return DL_OK;
}

/* One .ele data line (tokens t[0..nt)) into tet k. */
static int ele_line(lines *L, const tok *t, int npt, int64_t k, int base,
                    dl_mesh *m)
{
    int rc;
    long long v;
    for (int j = 0; j < 4; j++) {
        rc = tok_int(L, &t[1 + j], "node index", base,
                     (long long)m->np - 1 + base, &v);
        if (rc != DL_OK)
            return rc;
        m->tet[4 * k + j] = (int32_t)(v - base);
    }
    for (int j = 4; j < npt; j++)   /* mid-edge nodes: checked, not kept */
        if ((rc = tok_int(L, &t[1 + j], "node index", base,
                          (long long)m->np - 1 + base, &v)) != DL_OK)
            return rc;
    if (!m->periodic)
        return DL_OK;
    for (int j = 0; j < 12; j++) {
        if ((rc = tok_int(L, &t[1 + npt + j], "offset", -1, 1, &v)) != DL_OK)
            return rc;
        m->offset[12 * k + j] = (int8_t)v;
    }
    return DL_OK;
}

static int ele_tets(lines *L, int npt, int nattr, int base, dl_mesh *m)
{
    tok t[MAX_TOK];
    int nt, rc, ebase = 0, want = 1 + npt + nattr;
    size_t cap = 0, ocap = 0;
    for (int64_t k = 0; k < m->nt; k++) {
        if (reserve((void **)&m->tet, &cap, k, m->nt, 4 * sizeof(int32_t))
            || (m->periodic && reserve((void **)&m->offset, &ocap, k, m->nt,
                                       12)))
            return dl_err_set(L->err, DL_ENOMEM, "out of memory");
        if (!next_line(L, t, &nt))
            return dl_err_set(L->err, DL_EINPUT, "line %d: end of file after "
                              "%lld of %d tetrahedra", L->line, (long long)k,
                              (int)m->nt);
        if (nt != want)
            return dl_err_set(L->err, DL_EINPUT, "line %d: %d numbers, "
                              "expected %d (index, %d nodes, %d attributes)",
                              L->line, nt, want, npt, nattr);
        if ((rc = line_index(L, &t[0], "tetrahedron index", k, &ebase))
            != DL_OK || (rc = ele_line(L, t, npt, k, base, m)) != DL_OK)
            return rc;
    }
    return no_more(L, "tetrahedra", m->nt);
}

/* The .ele header: count, nodes per tet, attributes; and what periodic
 * meshes require of it. */
static int ele_header(lines *L, dl_mesh *m, long long h[3])
{
    static const char *const names[3] = {"number of tetrahedra",
                                         "nodes per tetrahedron",
                                         "number of attributes"};
    static const long long range[3][2] = {{0, MAX_ITEMS}, {4, 10},
                                          {0, MAX_TOK - 11}};
    int rc = header(L, ".ele", 3, names, range, h);
    if (rc != DL_OK)
        return rc;
    if (h[1] != 4 && h[1] != 10)
        return dl_err_set(L->err, DL_EINPUT, "line %d: nodes per tetrahedron "
                          "= %lld: must be 4 or 10", L->line, h[1]);
    if (L->bad_mark)
        return dl_err_set(L->err, DL_EINPUT, "line %d: unreadable '" MARK
                          "' comment (expected 3 positive numbers)",
                          L->bad_mark);
    if (L->periodic && !m->periodic) {
        m->periodic = 1;
        memcpy(m->box, L->box, sizeof m->box);
    }
    if (m->periodic && h[2] != 12)
        return dl_err_set(L->err, DL_EINPUT, "line %d: a periodic mesh needs "
                          "12 attributes per tetrahedron (the vertex "
                          "offsets), found %lld", L->line, h[2]);
    return DL_OK;
}

int dlj_parse_ele(const char *text, size_t len, int base, dl_mesh *m,
                  dl_err *err)
{
    lines L = {text, len, 0, 0, err, 0, {1, 1, 1}, 0};
    long long h[3] = {0, 4, 0};
    int rc = ele_header(&L, m, h);
    if (rc != DL_OK)
        return rc;
    m->nt = (int32_t)h[0];
    m->tet = NULL;
    m->offset = NULL;
    rc = ele_tets(&L, (int)h[1], (int)h[2], base, m);
    if (rc != DL_OK) {
        free(m->tet);
        free(m->offset);
        m->tet = NULL;
        m->offset = NULL;
        m->nt = 0;
    }
    return rc;
}

int dlj_read_node_file(const char *path, dl_mesh *m, int *base, dl_err *err)
{
    char *buf;
    size_t len;
    memset(m, 0, sizeof *m);
    int rc = dlj_read_all(path, &buf, &len, err);
    if (rc != DL_OK)
        return rc;
    rc = dlj_parse_node(buf, len, m, base, err);
    free(buf);
    return rc;
}

int dlj_read_ele_file(const char *path, int base, dl_mesh *m, dl_err *err)
{
    char *buf;
    size_t len;
    int rc = dlj_read_all(path, &buf, &len, err);
    if (rc != DL_OK)
        return rc;
    rc = dlj_parse_ele(buf, len, base, m, err);
    free(buf);
    return rc;
}

static void mark(FILE *f, int periodic, const double box[3])
{
    if (periodic)
        fprintf(f, "# " MARK " %.17g %.17g %.17g\n", box[0], box[1],
                box[2]);
}

int dlj_write_node(FILE *f, const double *xyz, int32_t np, int periodic,
                   const double box[3], dl_err *err)
{
    fprintf(f, "# desliver: %d points, 0-based\n", (int)np);
    mark(f, periodic, box);
    fprintf(f, "%d 3 0 0\n", (int)np);
    for (int32_t i = 0; i < np; i++) {
        const double *p = xyz + 3 * (int64_t)i;
        fprintf(f, "%d %.17g %.17g %.17g\n", (int)i, p[0], p[1], p[2]);
    }
    return dlj_check_write(f, err);
}

int dlj_write_ele(FILE *f, const dl_mesh *m, dl_err *err)
{
    int per = m->periodic && m->offset != NULL;
    fprintf(f, "# desliver: %d tetrahedra, node indices 0-based\n",
            (int)m->nt);
    if (per)
        fputs("# the 12 attributes are the vertex offsets ox oy oz of the 4 "
              "vertices:\n# vertex k sits at node + offset_k * box\n", f);
    mark(f, per, m->box);
    fprintf(f, "%d 4 %d\n", (int)m->nt, per ? 12 : 0);
    for (int32_t t = 0; t < m->nt; t++) {
        const int32_t *v = m->tet + 4 * (int64_t)t;
        fprintf(f, "%d %d %d %d %d", (int)t, (int)v[0], (int)v[1], (int)v[2],
                (int)v[3]);
        for (int j = 0; per && j < 12; j++)
            fprintf(f, " %d", m->offset[12 * (int64_t)t + j]);
        fputc('\n', f);
    }
    return dlj_check_write(f, err);
}
