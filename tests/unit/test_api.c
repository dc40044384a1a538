/* test_api.c: the api layer: JSON, .node/.ele and .vtu round trips (bit
 * for bit), every class of bad input with the place named in the message,
 * and the parse time of a 1M-point JSON file next to a strtod-only
 * baseline (printed, not asserted). Meshes here are synthetic (random
 * indices and offsets) where only the format matters, and real Delaunay
 * meshes (dl_delaunay) where quality or orientation matter. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clean.h"
#include "fileio.h"
#include "json_in.h"
#include "json_out.h"
#include "nodeele.h"
#include "orient.h"
#include "testhelp.h"
#include "vtu.h"

static uint64_t rng_state = 0x9E3779B97F4A7C15u;

static uint64_t rnd(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
}

static double unif(void)
{
    return (double)(rnd() >> 11) * 0x1p-53;
}

/* A finite double with random bits: every exponent, subnormals too. */
static double any_double(void)
{
    for (;;) {
        uint64_t b = rnd();
        double d;
        memcpy(&d, &b, sizeof d);
        if (isfinite(d))
            return d;
    }
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Output captured in memory. */
typedef struct membuf {
    char *s;
    size_t n;
    FILE *f;
} membuf;

static FILE *mb_open(membuf *b)
{
    b->s = NULL;
    b->n = 0;
    b->f = open_memstream(&b->s, &b->n);
    return b->f;
}

static void mb_close(membuf *b)
{
    fclose(b->f);
}

static int same_bits(const void *a, const void *b, size_t n)
{
    return n == 0 || (a != NULL && b != NULL && memcmp(a, b, n) == 0);
}

/* A synthetic mesh: random points, random distinct indices, offsets. */
static void synthetic(dl_mesh *m, int32_t np, int32_t nt, int periodic)
{
    memset(m, 0, sizeof *m);
    m->np = np;
    m->nt = nt;
    m->periodic = periodic;
    m->box[0] = 1;
    m->box[1] = 2.5;
    m->box[2] = 0.1;
    m->xyz = malloc(3 * (size_t)np * sizeof(double));
    m->tet = malloc(4 * (size_t)nt * sizeof(int32_t));
    m->offset = periodic ? malloc(12 * (size_t)nt) : NULL;
    for (int64_t i = 0; i < 3 * (int64_t)np; i++)
        m->xyz[i] = i % 7 == 0 ? any_double() : unif() * m->box[i % 3];
    for (int64_t t = 0; t < nt; t++) {
        for (int k = 0; k < 4; k++) {
            int32_t v;
            int dup;
            do {
                v = (int32_t)(rnd() % (uint64_t)np);
                dup = 0;
                for (int j = 0; j < k; j++)
                    dup |= m->tet[4 * t + j] == v;
            } while (dup);
            m->tet[4 * t + k] = v;
        }
        for (int j = 0; periodic && j < 12; j++)
            m->offset[12 * t + j] = (int8_t)((int)(rnd() % 3) - 1);
    }
}

static int same_mesh(const dl_mesh *a, const dl_mesh *b)
{
    return a->np == b->np && a->nt == b->nt && a->periodic == b->periodic
        && same_bits(a->box, b->box, sizeof a->box)
        && same_bits(a->xyz, b->xyz, 3 * (size_t)a->np * sizeof(double))
        && same_bits(a->tet, b->tet, 4 * (size_t)a->nt * sizeof(int32_t))
        && (!a->periodic || same_bits(a->offset, b->offset,
                                      12 * (size_t)a->nt));
}

static void test_json_points_roundtrip(void)
{
    dl_mesh m;
    synthetic(&m, 2000, 1, 0);
    double special[] = {0.0, -0.0, 0.1, 1e-300, 4.9e-324,
                        2.2250738585072014e-308, 1.7976931348623157e308,
                        -123456789.125, 1.0 / 3.0};
    memcpy(m.xyz, special, sizeof special);
    membuf b;
    dl_err err = {0, ""};
    mb_open(&b);
    int rc = dlj_write_points(b.f, m.xyz, m.np, 1, m.box, &err);
    mb_close(&b);
    CHECK(rc == DL_OK, "write_points: %s", err.msg);
    dlj_doc doc;
    rc = dlj_parse(b.s, b.n, &doc, &err);
    CHECK(rc == DL_OK, "parse: %s", err.msg);
    if (rc == DL_OK) {
        CHECK(doc.mesh.np == m.np, "np %d", (int)doc.mesh.np);
        CHECK(same_bits(doc.mesh.xyz, m.xyz, 3 * (size_t)m.np * 8),
              "coordinates differ after a round trip");
        CHECK(doc.mesh.periodic == 1 && !doc.has_tets, "periodic, no tets");
        CHECK(same_bits(doc.mesh.box, m.box, sizeof m.box), "box differs");
        CHECK(doc.opt.periodic == 1 && doc.opt.box[1] == 2.5,
              "options get periodic and box");
    }
    dlj_doc_free(&doc);
    dl_mesh_free(&m);
    free(b.s);
}

static void test_json_mesh_roundtrip(int periodic)
{
    dl_mesh m;
    synthetic(&m, 300, 1000, periodic);
    membuf b;
    dl_err err = {0, ""};
    mb_open(&b);
    int rc = dlj_write_mesh(b.f, &m, &err);
    mb_close(&b);
    CHECK(rc == DL_OK, "write_mesh: %s", err.msg);
    dlj_doc doc;
    rc = dlj_parse(b.s, b.n, &doc, &err);
    CHECK(rc == DL_OK, "parse mesh (periodic %d): %s", periodic, err.msg);
    if (rc == DL_OK) {
        CHECK(doc.has_tets, "has_tets");
        CHECK(same_mesh(&doc.mesh, &m), "mesh differs after a JSON round "
              "trip (periodic %d)", periodic);
        CHECK(dl_mesh_validate(&doc.mesh, &err) == DL_OK, "%s", err.msg);
    }
    dlj_doc_free(&doc);
    dl_mesh_free(&m);
    free(b.s);
}

/* A real Delaunay mesh of random points (bounded or periodic). */
static int delaunay_mesh(dl_mesh *m, int32_t np, int periodic)
{
    double *xyz = malloc(3 * (size_t)np * sizeof(double));
    const double box[3] = {1, 1, 1};
    for (int64_t i = 0; i < 3 * (int64_t)np; i++)
        xyz[i] = unif();
    dl_err err = {0, ""};
    int rc = dl_delaunay(xyz, np, periodic, box, m, &err);
    CHECK(rc == DL_OK, "dl_delaunay: %s", err.msg);
    free(xyz);
    return rc;
}

/* Every number of Q against the struct, through cJSON (which reads
 * numbers with strtod too: exact for %.17g). */
static int same_stat(const cJSON *o, const char *name, const dl_stat *s)
{
    const cJSON *x = cJSON_GetObjectItem(o, name);
    const char *k[3] = {"min", "max", "mean"};
    double v[3] = {s->min, s->max, s->mean};
    for (int j = 0; j < 3; j++) {
        const cJSON *it = cJSON_GetObjectItem(x, k[j]);
        if (!isfinite(v[j]) ? !cJSON_IsNull(it)
                            : !cJSON_IsNumber(it) || it->valuedouble != v[j])
            return 0;
    }
    return 1;
}

static int same_counts(const cJSON *arr, const int64_t *c, int n)
{
    if (cJSON_GetArraySize(arr) != n)
        return 0;
    int i = 0;
    for (const cJSON *it = arr->child; it; it = it->next, i++)
        if (it->valuedouble != (double)c[i])
            return 0;
    return 1;
}

static void check_quality_json(const cJSON *q, const dl_quality *ref)
{
    CHECK(cJSON_GetObjectItem(q, "tets") != NULL
          && cJSON_GetObjectItem(q, "tets")->valuedouble
             == (double)ref->n_tets, "tets");
    CHECK(same_stat(q, "min_dihedral", &ref->min_dihedral), "min_dihedral");
    CHECK(same_stat(q, "max_dihedral", &ref->max_dihedral), "max_dihedral");
    CHECK(same_stat(q, "sigma", &ref->sigma), "sigma");
    CHECK(same_stat(q, "sigma_normalized", &ref->sigma_norm), "sigma_norm");
    CHECK(same_stat(q, "radius_edge", &ref->rho), "radius_edge");
    const cJSON *below = cJSON_GetObjectItem(q, "below");
    for (int i = 0; i < DL_N_THRESHOLDS; i++) {
        char key[16];
        snprintf(key, sizeof key, "%g", dl_quality_threshold(i));
        const cJSON *it = cJSON_GetObjectItem(below, key);
        CHECK(it && it->valuedouble == (double)ref->below[i], "below %s",
              key);
    }
    const cJSON *h = cJSON_GetObjectItem(q, "histograms");
    const cJSON *hd = cJSON_GetObjectItem(h, "min_dihedral");
    CHECK(same_counts(cJSON_GetObjectItem(hd, "counts"), ref->hist_dihedral,
                      DL_HIST_DIHEDRAL), "dihedral histogram");
    CHECK(cJSON_GetObjectItem(hd, "bin_width")->valuedouble == 1.0,
          "dihedral bin width 1");
    CHECK(same_counts(cJSON_GetObjectItem(cJSON_GetObjectItem(h,
          "sigma_normalized"), "counts"), ref->hist_sigma, DL_HIST_SIGMA),
          "sigma histogram");
    CHECK(same_counts(cJSON_GetObjectItem(cJSON_GetObjectItem(h,
          "radius_edge"), "counts"), ref->hist_rho, DL_HIST_RHO),
          "rho histogram");
}

/* A dl_result assembled by hand (the writer must not care who made it),
 * with rho = +inf in `before` to exercise the null rule. */
static void test_json_result(void)
{
    dl_result r;
    memset(&r, 0, sizeof r);
    if (delaunay_mesh(&r.mesh, 200, 1) != DL_OK)
        return;
    dl_mesh_quality(&r.mesh, &r.after);
    r.before = r.after;
    r.before.rho.max = INFINITY;
    r.max_impact_used = 0.1875;
    r.n_moved = 17;
    r.repair_rounds = 3;
    r.threads = 2;
    for (int i = 0; i < DL_N_PHASES; i++)
        r.seconds[i] = 0.001 * (i + 1);
    r.seconds_total = 1.0 / 3.0;
    membuf b;
    dl_err err = {0, ""};
    mb_open(&b);
    CHECK(dlj_write_result(b.f, &r, &err) == DL_OK, "%s", err.msg);
    mb_close(&b);
    cJSON *root = cJSON_ParseWithLength(b.s, b.n);
    CHECK(root != NULL, "result is valid JSON");
    const cJSON *q = cJSON_GetObjectItem(root, "quality");
    check_quality_json(cJSON_GetObjectItem(q, "after"), &r.after);
    check_quality_json(cJSON_GetObjectItem(q, "before"), &r.before);
    CHECK(cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetObjectItem(
          cJSON_GetObjectItem(q, "before"), "radius_edge"), "max")),
          "rho = inf is written as null");
    CHECK(cJSON_GetObjectItem(root, "max_impact_used")->valuedouble
          == 0.1875 && cJSON_GetObjectItem(root, "moved_points")->valuedouble
          == 17, "summary numbers");
    const cJSON *tm = cJSON_GetObjectItem(root, "timings");
    CHECK(cJSON_GetObjectItem(tm, "total")->valuedouble == 1.0 / 3.0
          && cJSON_GetObjectItem(tm, dl_phase_name(0)) != NULL, "timings");
    cJSON_Delete(root);
    dlj_doc doc;
    CHECK(dlj_parse(b.s, b.n, &doc, &err) == DL_OK, "result reads back as a "
          "mesh: %s", err.msg);
    CHECK(same_mesh(&doc.mesh, &r.mesh), "result mesh round trip");
    dlj_doc_free(&doc);
    free(b.s);
    mb_open(&b);
    CHECK(dlj_write_quality(b.f, &r.after, &err) == DL_OK, "%s", err.msg);
    mb_close(&b);
    root = cJSON_ParseWithLength(b.s, b.n);
    CHECK(root != NULL, "quality object is valid JSON");
    check_quality_json(root, &r.after);
    cJSON_Delete(root);
    free(b.s);
    dl_mesh_free(&r.mesh);
}

static void test_nodeele_roundtrip(int periodic)
{
    dl_mesh m, back;
    synthetic(&m, 500, 1500, periodic);
    membuf bn, be;
    dl_err err = {0, ""};
    mb_open(&bn);
    mb_open(&be);
    CHECK(dlj_write_node(bn.f, m.xyz, m.np, periodic, m.box, &err) == DL_OK
          && dlj_write_ele(be.f, &m, &err) == DL_OK, "%s", err.msg);
    mb_close(&bn);
    mb_close(&be);
    int base = -1;
    int rc = dlj_parse_node(bn.s, bn.n, &back, &base, &err);
    CHECK(rc == DL_OK && base == 0, "parse .node: %s", err.msg);
    if (rc == DL_OK) {
        rc = dlj_parse_ele(be.s, be.n, base, &back, &err);
        CHECK(rc == DL_OK, "parse .ele: %s", err.msg);
        if (!periodic)   /* the bounded box is not stored */
            memcpy(back.box, m.box, sizeof m.box);
        CHECK(rc == DL_OK && same_mesh(&back, &m),
              ".node/.ele round trip (periodic %d)", periodic);
    }
    dl_mesh_free(&back);
    /* the periodic marker in the .ele alone is enough */
    const char *tiny = "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
    if (periodic && dlj_parse_node(tiny, strlen(tiny), &back, &base, &err)
                    == DL_OK) {
        back.np = m.np;   /* indices of m must be in range */
        free(back.xyz);
        back.xyz = malloc(3 * (size_t)m.np * sizeof(double));
        memcpy(back.xyz, m.xyz, 3 * (size_t)m.np * sizeof(double));
        CHECK(dlj_parse_ele(be.s, be.n, 0, &back, &err) == DL_OK
              && back.periodic && same_mesh(&back, &m),
              "periodic from the .ele marker: %s", err.msg);
        dl_mesh_free(&back);
    }
    dl_mesh_free(&m);
    free(bn.s);
    free(be.s);
}

/* TetGen's own conventions: 1-based, attributes, markers, comments. */
static void test_node_tetgen_style(void)
{
    const char *node = "# a TetGen file\n\n5  3  2  1 # header\n"
                       "1  0 0 0   7 8  1\n2  1 0 0  7 8 0\n"
                       "   3 0 1 0 7 8 1\n4 0 0 1 7 8 1\n5 1 1 1 0 0 0\n";
    const char *ele = "2 4 1\n# comment\n1 1 2 3 4 9\n2 2 3 4 5 9\n";
    dl_mesh m;
    int base = -1;
    dl_err err = {0, ""};
    int rc = dlj_parse_node(node, strlen(node), &m, &base, &err);
    CHECK(rc == DL_OK && base == 1 && m.np == 5 && m.xyz[12] == 1,
          "1-based .node with attributes: %s", err.msg);
    if (rc != DL_OK)
        return;
    rc = dlj_parse_ele(ele, strlen(ele), base, &m, &err);
    CHECK(rc == DL_OK && m.nt == 2 && m.tet[0] == 0 && m.tet[7] == 4,
          "1-based .ele: %s", err.msg);
    CHECK(dl_mesh_validate(&m, &err) == DL_OK, "%s", err.msg);
    int64_t flipped = dlj_mesh_orient(&m);
    double p[4][3];
    int pos = 1;
    for (int32_t t = 0; t < m.nt; t++) {
        for (int k = 0; k < 4; k++)
            dl_mesh_vertex(&m, t, k, p[k]);
        double v = (p[1][0] - p[0][0]) * ((p[2][1] - p[0][1]) * (p[3][2]
                   - p[0][2]) - (p[2][2] - p[0][2]) * (p[3][1] - p[0][1]))
                 - (p[1][1] - p[0][1]) * ((p[2][0] - p[0][0]) * (p[3][2]
                   - p[0][2]) - (p[2][2] - p[0][2]) * (p[3][0] - p[0][0]))
                 + (p[1][2] - p[0][2]) * ((p[2][0] - p[0][0]) * (p[3][1]
                   - p[0][1]) - (p[2][1] - p[0][1]) * (p[3][0] - p[0][0]));
        pos &= v > 0;
    }
    CHECK(pos && flipped >= 0, "dlj_mesh_orient makes tets positive");
    CHECK(dlj_mesh_orient(&m) == 0, "orienting twice swaps nothing");
    dl_mesh_free(&m);
}

static void test_vtu_roundtrip(int periodic)
{
    dl_mesh m, back;
    if (delaunay_mesh(&m, 300, periodic) != DL_OK)
        return;
    double *orig = malloc(3 * (size_t)m.np * sizeof(double));
    for (int64_t i = 0; i < 3 * (int64_t)m.np; i++)
        orig[i] = m.xyz[i] - 1e-3 * unif();
    membuf b;
    dl_err err = {0, ""};
    mb_open(&b);
    CHECK(dlj_write_vtu(b.f, &m, orig, &err) == DL_OK, "%s", err.msg);
    mb_close(&b);
    int rc = dlj_parse_vtu(b.s, b.n, &back, &err);
    CHECK(rc == DL_OK, "parse .vtu (periodic %d): %s", periodic, err.msg);
    if (!periodic)
        memcpy(back.box, m.box, sizeof m.box);
    CHECK(rc == DL_OK && same_mesh(&back, &m), ".vtu round trip "
          "(periodic %d)", periodic);
    CHECK(strstr(b.s, "Name=\"displacement\"") != NULL
          && strstr(b.s, "Name=\"min_dihedral\"") != NULL
          && strstr(b.s, "Name=\"sigma_normalized\"") != NULL,
          "vtu has the displacement and quality arrays");
    if (rc == DL_OK) {
        dl_quality q1, q2;
        dl_mesh_quality(&m, &q1);
        dl_mesh_quality(&back, &q2);
        CHECK(q1.min_dihedral.min == q2.min_dihedral.min
              && q1.sigma.mean == q2.sigma.mean, "same quality from .vtu");
    }
    dl_mesh_free(&back);
    dl_mesh_free(&m);
    free(orig);
    free(b.s);
}

/* ---- bad inputs -------------------------------------------------------- */

/* Parses text (and, when validate, runs dlj_doc_validate): the expected
 * code and every fragment (NULL-terminated list) in the message. */
static void bad_json(const char *text, int validate, int code,
                     const char *frag1, const char *frag2)
{
    dlj_doc doc;
    dl_err err = {0, ""};
    int rc = dlj_parse(text, strlen(text), &doc, &err);
    if (rc == DL_OK && validate)
        rc = dlj_doc_validate(&doc, &err);
    dlj_doc_free(&doc);
    int ok = code == 0 ? (rc == DL_EINPUT || rc == DL_EGEOM) : rc == code;
    CHECK(ok, "%.60s: rc %d (%s)", text, rc, err.msg);
    CHECK(frag1 == NULL || strstr(err.msg, frag1) != NULL,
          "%.60s: message '%s' lacks '%s'", text, err.msg, frag1);
    CHECK(frag2 == NULL || strstr(err.msg, frag2) != NULL,
          "%.60s: message '%s' lacks '%s'", text, err.msg, frag2);
}

/* "malformed JSON at byte N" with N the offset of marker in text. */
static void bad_syntax(const char *text, const char *marker, const char *why)
{
    char frag[64];
    const char *at = *marker ? strstr(text, marker) : NULL;
    snprintf(frag, sizeof frag, "malformed JSON at byte %zu",
             at ? (size_t)(at - text) : strlen(text));
    bad_json(text, 0, DL_EINPUT, frag, why);
    dl_err err = {0, ""};
    dlj_doc doc;
    dlj_parse(text, strlen(text), &doc, &err);
    CHECK(dlj_is_syntax_error(&err), "%s: a syntax error", text);
}

static void test_bad_syntax(void)
{
    bad_syntax("{\"points\": [[0,0,0] [1,1,1]]}", "[1,1,1]", "expected ','");
    bad_syntax("{\"points\": [[0,0,0],]}", "]}", "expected a value");
    bad_syntax("{\"points\": [[0,0,0]", "", "");
    bad_syntax("", "", "empty document");
    bad_syntax("[1,2]", "[1", "object");
    bad_syntax("{\"a\": tru}", "tru}", "literal");
    bad_syntax("{\"a\": \"x}", "", "unterminated string");
    bad_syntax("{\"a\": 01}", "1}", "expected ','");
    bad_syntax("{\"a\": 1.}", "}", "digit after");
    bad_syntax("{\"a\": -}", "}", "invalid number");
    bad_syntax("{\"points\": [[0,0,0x1]]}", "x1", "expected ','");
    bad_syntax("{\"a\": 1} x", "x", "after the top-level object");
    bad_syntax("{\"a\": 1,}", "}", "expected a string key");
    bad_syntax("{\"a\" 1}", "1}", "expected ':'");
    bad_syntax("{\"a\": \"\\q\"}", "q\"", "escape");
    bad_syntax("{\"a\": \"tab\there\"}", "\there", "control character");
    char deep[700];
    memset(deep, '[', sizeof deep);
    memcpy(deep, "{\"a\": ", 6);
    deep[sizeof deep - 1] = '\0';
    bad_json(deep, 0, DL_EINPUT, "malformed JSON at byte", "nesting");
    /* the error inside a big array is found too, not only around it */
    bad_syntax("{\"tetrahedra\": [[0,1,2,3],[0,1,2 3]]}", "3]]", "','");
}

static void test_bad_shapes(void)
{
    const char *pts = "[[0,0,0],[1,0,0],[0,1,0],[0,0,1]";
    char buf[512];
    bad_json("{\"points\": [[0,0,0],[1,0]]}", 0, DL_EINPUT,
             "points[1] has 2 coordinates, expected 3", NULL);
    bad_json("{\"points\": [[0,0,0,4,5]]}", 0, DL_EINPUT,
             "points[0] has 5 coordinates, expected 3", NULL);
    bad_json("{\"points\": [[0,0,0],5]}", 0, DL_EINPUT,
             "points[1]: expected an array of 3 coordinates", NULL);
    bad_json("{\"points\": {}}", 0, DL_EINPUT, "points: expected an array",
             NULL);
    bad_json("{\"periodic\": false}", 0, DL_EINPUT, "points: missing", NULL);
    bad_json("{\"points\": [[0,0,0],[0,\"1\",0]]}", 0, DL_EINPUT,
             "points[1][1]: not a number", NULL);
    bad_json("{\"points\": [[0,0,0],[0,null,0]]}", 0, DL_EINPUT,
             "points[1][1]: not a number", NULL);
    bad_json("{\"points\": [[0,0,0],[1,1,1],[2,2,2],[3,1e999,3]]}", 0,
             DL_EINPUT, "points[3][1] = 1e999: not a finite number", NULL);
    bad_json("{\"points\": [[0,0,-1e400]]}", 0, DL_EINPUT,
             "points[0][2] = -1e400: not a finite number", NULL);
    bad_json("{\"points\": [], \"points\": []}", 0, DL_EINPUT,
             "points: duplicate key", NULL);
    snprintf(buf, sizeof buf, "{\"points\": %s], \"tetrahedra\": "
             "[[0,1,2,3],[0,1,2.5,3]]}", pts);
    bad_json(buf, 0, DL_EINPUT, "tetrahedra[1][2] = 2.5: not an integer", NULL);
    snprintf(buf, sizeof buf, "{\"points\": %s], \"tetrahedra\": "
             "[[0,1,2,-3]]}", pts);
    bad_json(buf, 0, DL_EINPUT, "tetrahedra[0][3] = -3: negative", NULL);
    snprintf(buf, sizeof buf, "{\"points\": %s], \"tetrahedra\": "
             "[[0,1,2,9]]}", pts);
    bad_json(buf, 1, DL_EINPUT, "tetrahedra[0][3] = 9", "out of range");
    snprintf(buf, sizeof buf, "{\"points\": %s], \"periodic\": true, "
             "\"tetrahedra\": [[0,1,2,3]], \"offsets\": [[[0,0,0],[0,0,0],"
             "[0,0,2],[0,0,0]]]}", pts);
    bad_json(buf, 0, DL_EINPUT, "offsets[0][2][2] = 2", "-1, 0 or 1");
    snprintf(buf, sizeof buf, "{\"points\": %s], \"periodic\": true, "
             "\"tetrahedra\": [[0,1,2,3]], \"offsets\": [[[0,0,0],[0,0,0],"
             "[0,0,0]]]}", pts);
    bad_json(buf, 0, DL_EINPUT, "offsets[0] has 3 vectors, expected 4", NULL);
    snprintf(buf, sizeof buf, "{\"points\": %s], \"periodic\": true, "
             "\"tetrahedra\": [[0,1,2,3]]}", pts);
    bad_json(buf, 0, DL_EINPUT, "offsets: missing", NULL);
    snprintf(buf, sizeof buf, "{\"points\": %s], \"tetrahedra\": [], "
             "\"offsets\": []}", pts);
    bad_json(buf, 0, DL_EINPUT, "offsets", "periodic");
    bad_json("{\"points\": [], \"box\": [1, 0, 1]}", 0, DL_EINPUT,
             "box[1] = 0", NULL);
    bad_json("{\"points\": [], \"box\": [1, 1]}", 0, DL_EINPUT,
             "box: expected an array of 3 numbers", NULL);
    bad_json("{\"points\": [], \"periodic\": 1}", 0, DL_EINPUT,
             "periodic: expected true or false", NULL);
}

static void test_bad_options(void)
{
    const char *p = "{\"points\": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "
                    "\"options\": ";
    const char *cases[][2] = {
        {"{\"foo\": 1}", "options.foo: unknown option"},
        {"{\"max_impact\": \"0.2\"}", "options.max_impact: expected a number"},
        {"{\"target_dihedral\": true}", "options.target_dihedral: expected"},
        {"{\"seed\": -1}", "options.seed: expected an integer"},
        {"{\"seed\": 1.5}", "options.seed: expected an integer"},
        {"{\"threads\": \"2\"}", "options.threads: expected an integer"},
        {"{\"peel\": 1}", "options.peel: expected true or false"},
        {"{\"snap_box\": \"yes\"}", "options.snap_box: expected true or"},
        {"{\"pass\": 0}", "options.pass: expected true or false"},
        {"{\"pass\": true, \"pass\": false}", "options.pass: duplicate"},
        {"{\"seed\": 1, \"seed\": 2}", "options.seed: duplicate"},
        {"[1]", "options: expected an object"},
        {"{\"max_impact\": 0.7}", "options.max_impact = 0.69"},
        {"{\"time_limit\": -1}", "options.time_limit = -1"},
    };
    char buf[256];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(buf, sizeof buf, "%s%s}", p, cases[i][0]);
        bad_json(buf, 1, DL_EINPUT, cases[i][1], NULL);
    }
    /* good options apply; unknown top-level keys and escaped keys work */
    snprintf(buf, sizeof buf, "%s{\"max_impact\": 0.125, \"seed\": 42, "
             "\"peel\": false, \"threads\": 3, \"snap_box\": true, "
             "\"pass\": false}, "
             "\"extra\": {\"x\": [1]}, "
             "\"p\\u0065riodic\": false}", p);
    dlj_doc doc;
    dl_err err = {0, ""};
    int rc = dlj_parse(buf, strlen(buf), &doc, &err);
    CHECK(rc == DL_OK && doc.opt.max_impact == 0.125 && doc.opt.seed == 42
          && doc.opt.peel == 0 && doc.opt.threads == 3
          && doc.opt.snap_box == 1 && doc.opt.pass == 0,
          "options apply: %s", err.msg);
    CHECK(rc == DL_OK && dlj_doc_validate(&doc, &err) == DL_OK,
          "a valid document validates: %s", err.msg);
    dlj_doc_free(&doc);
    /* a byte order mark is skipped */
    snprintf(buf, sizeof buf, "\xEF\xBB\xBF%s{}}", p);
    rc = dlj_parse(buf, strlen(buf), &doc, &err);
    CHECK(rc == DL_OK && doc.mesh.np == 4, "BOM: %s", err.msg);
    dlj_doc_free(&doc);
}

static void test_bad_geometry(void)
{
    bad_json("{\"points\": [[0,0,0],[1,0,0],[0,1,0]]}", 1, 0, NULL, NULL);
    bad_json("{\"points\": [[0,0,0],[1,0,0],[0,1,0],[1,1,0],[2,3,0]]}", 1, 0,
             NULL, NULL);
    bad_json("{\"points\": [[0,0,0],[1,1,1],[2,2,2],[3,3,3],[-1,-1,-1]]}", 1,
             0, NULL, NULL);
    bad_json("{\"points\": [[0,0,0],[1,0,0],[0,1,0],[0,0,1],[1,0,0]]}", 1, 0,
             "points[1]", "points[4]");
    bad_json("{\"points\": [[0.1,0.1,0.1],[0.5,0.2,0.1],[0.2,0.6,0.3],"
             "[0.3,0.2,1.5],[0.7,0.7,0.7]], \"periodic\": true}", 1, 0,
             "points[3][2]", NULL);
    bad_json("{\"points\": [[0.1,0.1,0.1],[0.5,0.2,0.1],[0.2,0.6,0.3],"
             "[0.3,0.2,-0.5],[0.7,0.7,0.7]], \"periodic\": true}", 1, 0,
             "points[3][2]", NULL);
    bad_json("{\"points\": [[0.1,0.1,0.1],[0.5,0.2,0.1],[0.2,0.6,0.3],"
             "[0.3,1.5,0.5],[0.7,0.7,0.7]], \"periodic\": true, "
             "\"box\": [2, 1, 2]}", 1, 0, "points[3][1]", NULL);
}

/* .node/.ele/.vtu text that must fail with the line (or place) named. */
static void bad_node(const char *node, const char *frag)
{
    dl_mesh m;
    int base;
    dl_err err = {0, ""};
    int rc = dlj_parse_node(node, strlen(node), &m, &base, &err);
    CHECK(rc == DL_EINPUT && strstr(err.msg, frag) != NULL,
          "node %.40s: rc %d '%s', want '%s'", node, rc, err.msg, frag);
    dl_mesh_free(&m);
}

static void bad_ele(const char *ele, const char *frag)
{
    const char *node = "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
    dl_mesh m;
    int base;
    dl_err err = {0, ""};
    if (dlj_parse_node(node, strlen(node), &m, &base, &err) != DL_OK)
        return;
    int rc = dlj_parse_ele(ele, strlen(ele), base, &m, &err);
    CHECK(rc == DL_EINPUT && strstr(err.msg, frag) != NULL,
          "ele %.40s: rc %d '%s', want '%s'", ele, rc, err.msg, frag);
    dl_mesh_free(&m);
}

static void bad_vtu(const char *vtu, const char *frag)
{
    dl_mesh m;
    dl_err err = {0, ""};
    int rc = dlj_parse_vtu(vtu, strlen(vtu), &m, &err);
    CHECK(rc == DL_EINPUT && strstr(err.msg, frag) != NULL,
          "vtu: rc %d '%s', want '%s'", rc, err.msg, frag);
    dl_mesh_free(&m);
}

static void test_bad_files(void)
{
    bad_node("", "empty .node");
    bad_node("3 2 0 0\n", "line 1: dimension");
    bad_node("# c\n2 3 0 0\n0 0 0 0\n2 1 1 1\n", "line 4: point index 2, "
             "expected 1");
    bad_node("2 3 0 0\n0 0 0 0\n1 1 x 1\n", "line 3: y = x: not a number");
    bad_node("2 3 0 0\n0 0 0 0\n1 1 1e999 1\n", "line 3: y = 1e999: not a "
             "finite");
    bad_node("2 3 0 0\n0 0 0 0\n1 1 1\n", "line 3: 3 numbers");
    bad_node("3 3 0 0\n0 0 0 0\n1 1 1 1\n", "end of file after 2 of 3");
    bad_node("1 3 0 0\n0 0 0 0\n1 1 1 1\n", "line 3: unexpected data");
    bad_node("1 3 0 0\n5 0 0 0\n", "line 2: first point index is 5");
    /* a huge announced count is not allocated up front */
    bad_node("500000000 3 0 0\n0 0 0 0\n", "after 1 of 500000000 points");
    bad_node("# desliver periodic box 1 -1 1\n1 3 0 0\n0 0 0 0\n",
             "line 1: unreadable");
    bad_ele("1 4 0\n0 0 1 2 4\n", "line 2: node index = 4");
    bad_ele("1 4 0\n0 0 1 2\n", "line 2: 4 numbers, expected 5");
    bad_ele("1 3 0\n", "line 1: nodes per tetrahedron");
    bad_ele("1 4 0\n0 0 1 2 3.5\n", "line 2: node index = 3.5: not an int");
    bad_ele("# desliver periodic box 1 1 1\n1 4 0\n0 0 1 2 3\n",
            "12 attributes");
    bad_ele("# desliver periodic box 1 1 1\n1 4 12\n0 0 1 2 3 0 0 0 0 0 0 "
            "0 0 0 0 0 2\n", "line 3: offset = 2");
    const char *head = "<?xml version=\"1.0\"?>\n<VTKFile type=\""
                       "UnstructuredGrid\">\n<UnstructuredGrid>\n"
                       "<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">\n";
    const char *pts = "<Points><DataArray type=\"Float64\" "
                      "NumberOfComponents=\"3\" format=\"ascii\">\n"
                      "0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>\n";
    char buf[1024];
    snprintf(buf, sizeof buf, "%s%s<Cells><DataArray Name=\"connectivity\" "
             "format=\"binary\">AAAA</DataArray></Cells>", head, pts);
    bad_vtu(buf, "line 7: DataArray connectivity has format=\"binary\"");
    snprintf(buf, sizeof buf, "%s%s<Cells><DataArray Name=\"connectivity\" "
             "format=\"ascii\">0 1 2 3</DataArray><DataArray Name=\"offsets\" "
             "format=\"ascii\">4</DataArray><DataArray Name=\"types\" "
             "format=\"ascii\">5</DataArray></Cells></Piece>"
             "</UnstructuredGrid></VTKFile>", head, pts);
    bad_vtu(buf, "only tetrahedra");
    snprintf(buf, sizeof buf, "%s%s</Piece></UnstructuredGrid></VTKFile>",
             head, pts);
    bad_vtu(buf, "missing Points or Cells");
    bad_vtu("<VTKFile type=\"PolyData\">", "line 1: not a VTK "
            "UnstructuredGrid");
    snprintf(buf, sizeof buf, "%s%s<Cells><DataArray Name=\"connectivity\" "
             "format=\"ascii\">0 1 2 abc</DataArray>", head, pts);
    bad_vtu(buf, "line 7: DataArray connectivity: not a number");
}

static void test_files(void)
{
    dlj_doc doc;
    dl_err err = {0, ""};
    int rc = dlj_read_json_file("/nonexistent/x.json", &doc, &err);
    CHECK(rc == DL_EIO && strstr(err.msg, "cannot open") != NULL,
          "missing file: %d %s", rc, err.msg);
    dl_mesh m;
    err.code = DL_OK;
    rc = dlj_read_vtu_file("/", &m, &err);
    CHECK(rc == DL_EIO, "a directory: %d %s", rc, err.msg);
}

/* ---- never a crash ----------------------------------------------------- */

/* One random edit of text (len bytes, at most cap): a byte changed to one
 * of JSON's, XML's or TetGen's own characters, deleted, or duplicated. */
static size_t mutate(char *t, size_t len, size_t cap)
{
    static const char alphabet[] = "{}[],:\"\\-+.eE0123456789 \n#<>/=tfn";
    size_t at = len ? (size_t)(rnd() % len) : 0;
    switch (rnd() % 3) {
    case 0:
        if (len)
            t[at] = alphabet[rnd() % (sizeof alphabet - 1)];
        return len;
    case 1:
        if (len)
            memmove(t + at, t + at + 1, len - at - 1);
        return len ? len - 1 : 0;
    default:
        if (len + 1 >= cap)
            return len;
        memmove(t + at + 1, t + at, len - at);
        return len + 1;
    }
}

/* Parses mutated copies of a valid text with parser kind: every outcome
 * is success or DL_EINPUT (DL_ERANGE) with a message; ASan/UBSan watch for
 * the rest. */
static void fuzz(const char *text, int kind, int rounds)
{
    size_t cap = strlen(text) + 64;
    char *t = malloc(cap);
    int bad = 0;
    for (int r = 0; r < rounds; r++) {
        size_t len = strlen(text);
        memcpy(t, text, len);
        for (int k = 1 + (int)(rnd() % 4); k > 0; k--)
            len = mutate(t, len, cap);
        dl_err err = {0, ""};
        dlj_doc doc;
        dl_mesh m;
        int base, rc;
        if (kind == 0) {
            rc = dlj_parse(t, len, &doc, &err);
            dlj_doc_free(&doc);
        } else if (kind == 1) {
            rc = dlj_parse_node(t, len, &m, &base, &err);
            if (rc == DL_OK)
                rc = dlj_parse_ele(t, len, base, &m, &err);
            dl_mesh_free(&m);
        } else {
            rc = dlj_parse_vtu(t, len, &m, &err);
            dl_mesh_free(&m);
        }
        bad += !(rc == DL_OK || ((rc == DL_EINPUT || rc == DL_ERANGE)
                                 && err.msg[0] != '\0'));
    }
    CHECK(bad == 0, "fuzz kind %d: %d mutated inputs gave an odd answer",
          kind, bad);
    free(t);
}

static void test_fuzz(void)
{
    dl_mesh m;
    membuf b;
    dl_err err = {0, ""};
    int rounds = test_fast() ? 500 : 3000;
    synthetic(&m, 6, 3, 1);
    mb_open(&b);
    dlj_write_mesh(b.f, &m, &err);
    mb_close(&b);
    char *end = strrchr(b.s, '}'), *doc = malloc(b.n + 100);
    if (end != NULL && doc != NULL) {   /* add options and an unknown key */
        snprintf(doc, b.n + 100, "%.*s, \"options\": {\"seed\": 3, "
                 "\"peel\": true}, \"x\": [\"\\u00e9\"]}", (int)(end - b.s),
                 b.s);
        fuzz(doc, 0, rounds);
    }
    free(doc);
    free(b.s);
    mb_open(&b);
    dlj_write_node(b.f, m.xyz, m.np, 1, m.box, &err);
    mb_close(&b);
    fuzz(b.s, 1, rounds);
    free(b.s);
    dl_mesh_free(&m);
    for (int per = 0; per < 2; per++) {   /* small bounded, big periodic */
        if (delaunay_mesh(&m, per ? 300 : 8, per) != DL_OK)
            return;
        mb_open(&b);
        dlj_write_vtu(b.f, &m, m.xyz, &err);
        mb_close(&b);
        fuzz(b.s, 2, per ? rounds / 10 : rounds / 3);
        free(b.s);
        dl_mesh_free(&m);
    }
}

/* ---- speed ------------------------------------------------------------- */

/* strtod over every number of the text: the floor any exact parser of
 * this format has to pay. */
static double strtod_baseline(const char *s, size_t n, size_t *count)
{
    double t0 = now(), sum = 0;
    *count = 0;
    for (size_t i = 0; i < n;) {
        char c = s[i];
        if (c == '-' || (c >= '0' && c <= '9')) {
            char *end;
            sum += strtod(s + i, &end);
            i = (size_t)(end - s);
            (*count)++;
        } else {
            i++;
        }
    }
    double t = now() - t0;
    return sum == 12345.678 ? -t : t;   /* keeps the loop from vanishing */
}

static void test_parse_speed(void)
{
    int32_t np = test_fast() ? 100000 : 1000000;
    double *xyz = malloc(3 * (size_t)np * sizeof(double));
    for (int64_t i = 0; i < 3 * (int64_t)np; i++)
        xyz[i] = unif();
    const double box[3] = {1, 1, 1};
    membuf b;
    dl_err err = {0, ""};
    mb_open(&b);
    double t0 = now();
    CHECK(dlj_write_points(b.f, xyz, np, 1, box, &err) == DL_OK, "write");
    mb_close(&b);
    double tw = now() - t0;
    dlj_doc doc;
    t0 = now();
    int rc = dlj_parse(b.s, b.n, &doc, &err);
    double tp = now() - t0;
    CHECK(rc == DL_OK && doc.mesh.np == np
          && same_bits(doc.mesh.xyz, xyz, 3 * (size_t)np * 8),
          "big round trip: %s", err.msg);
    dlj_doc_free(&doc);
    size_t count;
    double tb = strtod_baseline(b.s, b.n, &count);
    printf("json %d points (%.1f MB): write %.3f s, parse %.3f s, strtod "
           "alone %.3f s (%zu numbers)\n", (int)np, (double)b.n / 1e6, tw,
           tp, fabs(tb), count);
    /* cJSON's DOM on a tenth of it, for scale */
    size_t cut = b.n / 10;
    while (cut > 0 && strncmp(b.s + cut, ",\n    [", 7) != 0)
        cut--;
    memcpy(b.s + cut, "]}", 2);
    t0 = now();
    cJSON *dom = cJSON_ParseWithLength(b.s, cut + 2);
    double tc = now() - t0;
    CHECK(dom != NULL, "cJSON parses the cut document");
    cJSON_Delete(dom);
    t0 = now();
    rc = dlj_parse(b.s, cut + 2, &doc, &err);
    double tp10 = now() - t0;
    CHECK(rc == DL_OK, "cut document: %s", err.msg);
    printf("json %d points: cJSON DOM %.3f s, dlj_parse %.3f s\n",
           (int)doc.mesh.np, tc, tp10);
    dlj_doc_free(&doc);
    free(b.s);
    free(xyz);
}

int main(void)
{
    test_json_points_roundtrip();
    test_json_mesh_roundtrip(0);
    test_json_mesh_roundtrip(1);
    test_json_result();
    test_nodeele_roundtrip(0);
    test_nodeele_roundtrip(1);
    test_node_tetgen_style();
    test_vtu_roundtrip(0);
    test_vtu_roundtrip(1);
    test_bad_syntax();
    test_bad_shapes();
    test_bad_options();
    test_bad_geometry();
    test_bad_files();
    test_files();
    test_fuzz();
    test_parse_speed();
    TEST_REPORT("test_api");
}
