/* report.c: see report.h. The scanner only needs to find where each
 * top-level value ends, so it tracks string state and bracket depth, and
 * leaves the checking of what it keeps to cJSON (small). */
#include "report.h"

#include <cjson/cJSON.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "spool.h"
#include "svg.h"

typedef struct scan {
    FILE *in;
    long long pos;   /* bytes consumed, for messages */
    dls_buf *keep;   /* NULL while skipping */
    size_t kept, max;
} scan;

static int next(scan *s)
{
    int c = getc_unlocked(s->in);
    if (c != EOF) {
        s->pos++;
        if (s->keep != NULL) {
            char ch = (char)c;
            if (++s->kept > s->max)
                s->keep = NULL;   /* too big: the caller drops it */
            else
                dls_buf_add(s->keep, &ch, 1);
        }
    }
    return c;
}

static int skip_ws(scan *s)
{
    int c;
    do {
        c = getc_unlocked(s->in);
        if (c != EOF)
            s->pos++;
    } while (c == ' ' || c == '\n' || c == '\r' || c == '\t');
    return c;
}

/* After the opening quote (already consumed and kept). */
static int string_rest(scan *s)
{
    for (;;) {
        int c = next(s);
        if (c == EOF)
            return -1;
        if (c == '"')
            return 0;
        if (c == '\\' && next(s) == EOF)
            return -1;
    }
}

/* One value whose first character c was read but not yet kept. Returns
 * the character after it (read, not kept) or -1 on malformed input. */
static int value(scan *s, int c)
{
    if (s->keep != NULL) {
        char ch = (char)c;
        s->kept++;
        dls_buf_add(s->keep, &ch, 1);
    }
    if (c == '"')
        return string_rest(s) == 0 ? skip_ws(s) : -1;
    if (c == '{' || c == '[') {
        int depth = 1;
        while (depth > 0) {
            int d = next(s);
            if (d == EOF)
                return -1;
            if (d == '"' && string_rest(s) != 0)
                return -1;
            depth += (d == '{' || d == '[') - (d == '}' || d == ']');
        }
        return skip_ws(s);
    }
    for (;;) {   /* number, true, false, null */
        int d = getc_unlocked(s->in);
        if (d == EOF)
            return -1;
        s->pos++;
        if (d == ',' || d == '}' || d == ' ' || d == '\n' || d == '\r' ||
            d == '\t')
            return d == ',' || d == '}' ? d : skip_ws(s);
        if (s->keep != NULL) {
            char ch = (char)d;
            s->kept++;
            dls_buf_add(s->keep, &ch, 1);
        }
    }
}

static int big_key(const char *k)
{
    return strcmp(k, "\"points\"") == 0 || strcmp(k, "\"tetrahedra\"") == 0 ||
           strcmp(k, "\"offsets\"") == 0;
}

/* One "key": value member, kept into out when small. c is the quote. */
static int member(scan *s, dls_buf *out, int *first)
{
    dls_buf m;
    dls_buf_init(&m);
    s->keep = &m;
    s->kept = 0;
    size_t max = s->max;
    s->max = 4096;   /* keys are short */
    dls_buf_add(&m, "\"", 1);
    int ok = string_rest(s) == 0 && s->keep != NULL;
    s->max = max;
    int c = ok ? skip_ws(s) : -1;
    if (c != ':') {
        dls_buf_free(&m);
        return -1;
    }
    int keep = !big_key(m.data);
    dls_buf_add(&m, ": ", 2);
    s->keep = keep ? &m : NULL;
    s->kept = 0;
    c = value(s, skip_ws(s));
    if (c >= 0 && s->keep != NULL) {
        dls_buf_puts(out, *first ? "\n  " : ",\n  ");
        dls_buf_add(out, m.data, m.len);
        *first = 0;
    }
    s->keep = NULL;
    dls_buf_free(&m);
    return c;
}

int dls_report_scan(FILE *in, size_t max_member, dls_buf *out, dl_err *err)
{
    scan s = { in, 0, NULL, 0, max_member };
    int first = 1;
    int c = skip_ws(&s);
    if (c != '{')
        return dl_err_set(err, DL_EINPUT, "result: expected an object");
    dls_buf_puts(out, "{");
    c = skip_ws(&s);
    while (c == '"') {
        c = member(&s, out, &first);
        if (c == ',' && (c = skip_ws(&s)) != '"')
            c = -1;   /* a trailing comma */
        else if (c != '"' && c != '}')
            c = -1;
    }
    if (c != '}')
        return dl_err_set(err, DL_EINPUT, "result: malformed JSON near "
                          "byte %lld", s.pos);
    dls_buf_puts(out, "\n}\n");
    return dls_buf_ok(out) == DL_OK ? DL_OK
                                    : dl_err_set(err, DL_ENOMEM,
                                                 "out of memory");
}

int dls_report_extract(const char *result, const char *dir, dl_err *err)
{
    FILE *f = fopen(result, "rbe");
    if (f == NULL)
        return dl_err_set(err, DL_EIO, "cannot open %s", result);
    setvbuf(f, NULL, _IOFBF, 1 << 20);
    dls_buf b;
    dls_buf_init(&b);
    int rc = dls_report_scan(f, (size_t)1 << 20, &b, err);
    fclose(f);
    if (rc == DL_OK)
        rc = dls_spool_write(dir, "report.json", b.data, b.len,
                             DLS_SYNC_FILE, err);
    dls_buf_free(&b);
    return rc;
}

/* ---- the picture ---- */

typedef struct side {
    int64_t *counts;
    int n;
    double lo, width;
} side;

static const cJSON *get(const cJSON *o, const char *k)
{
    return cJSON_GetObjectItemCaseSensitive(o, k);
}

/* quality.<which>.histograms.<name> into sd (counts malloc'd). */
static int read_hist(const cJSON *quality, const char *which,
                     const char *name, side *sd)
{
    memset(sd, 0, sizeof *sd);
    const cJSON *h = get(get(get(quality, which), "histograms"), name);
    const cJSON *counts = get(h, "counts");
    const cJSON *w = get(h, "bin_width"), *lo = get(h, "lo");
    if (!cJSON_IsArray(counts) || !cJSON_IsNumber(w))
        return DL_EINPUT;
    int n = cJSON_GetArraySize(counts);
    sd->counts = calloc(n > 0 ? (size_t)n : 1, sizeof *sd->counts);
    if (sd->counts == NULL)
        return DL_ENOMEM;
    int i = 0;
    const cJSON *c;
    cJSON_ArrayForEach(c, counts) {
        sd->counts[i++] = cJSON_IsNumber(c) ? (int64_t)c->valuedouble : 0;
    }
    sd->n = n;
    sd->width = w->valuedouble;
    sd->lo = cJSON_IsNumber(lo) ? lo->valuedouble : 0;
    return DL_OK;
}

static double stat(const cJSON *quality, const char *which,
                   const char *name, const char *field)
{
    const cJSON *v = get(get(get(quality, which), name), field);
    return cJSON_IsNumber(v) ? v->valuedouble : 0;
}

static void subtitle(const cJSON *doc, const cJSON *q, char *out, size_t n)
{
    const cJSON *imp = get(doc, "max_impact_used");
    const cJSON *bt = get(get(q, "before"), "tets");
    const cJSON *at = get(get(q, "after"), "tets");
    snprintf(out, n, "before: %.0f tets, min dihedral %.2f deg; after: "
             "%.0f tets, min dihedral %.2f deg; max impact used %.4f",
             cJSON_IsNumber(bt) ? bt->valuedouble : 0,
             stat(q, "before", "min_dihedral", "min"),
             cJSON_IsNumber(at) ? at->valuedouble : 0,
             stat(q, "after", "min_dihedral", "min"),
             cJSON_IsNumber(imp) ? imp->valuedouble : 0);
}

static const struct {
    const char *key, *title, *xlabel;
} panels[] = {
    { "min_dihedral", "Minimum dihedral angle per tetrahedron",
      "minimum dihedral angle (degrees)" },
    { "sigma_normalized", "Volume-edge ratio sigma = V / L^3 (regular = 1)",
      "normalized sigma" },
    { "radius_edge", "Radius-edge ratio rho = R / L",
      "circumradius / shortest edge" },
};
#define N_PANELS 3

int dls_report_svg(const char *report, size_t len, const char *id,
                   dls_buf *out, dl_err *err)
{
    cJSON *doc = cJSON_ParseWithLength(report, len);
    const cJSON *q = get(doc, "quality");
    if (!cJSON_IsObject(q)) {
        cJSON_Delete(doc);
        return dl_err_set(err, DL_EINPUT, "report: no quality object");
    }
    side sd[N_PANELS][2];
    dls_hist h[N_PANELS];
    int rc = DL_OK;
    for (int p = 0; p < N_PANELS; p++) {
        int rb = read_hist(q, "before", panels[p].key, &sd[p][0]);
        int ra = read_hist(q, "after", panels[p].key, &sd[p][1]);
        if (rb == DL_ENOMEM || ra == DL_ENOMEM)
            rc = DL_ENOMEM;
        const side *ref = sd[p][1].n ? &sd[p][1] : &sd[p][0];
        h[p] = (dls_hist){ panels[p].title, panels[p].xlabel, ref->lo,
                           ref->width, ref->n,
                           sd[p][0].n == ref->n ? sd[p][0].counts : NULL,
                           sd[p][1].n == ref->n ? sd[p][1].counts : NULL };
    }
    char title[128], sub[256];
    snprintf(title, sizeof title, "desliver quality report, job %s", id);
    subtitle(doc, q, sub, sizeof sub);
    if (rc == DL_OK) {
        dls_svg_report(out, title, sub, h, N_PANELS);
        rc = dls_buf_ok(out);
    }
    for (int p = 0; p < N_PANELS; p++) {
        free(sd[p][0].counts);
        free(sd[p][1].counts);
    }
    cJSON_Delete(doc);
    return rc == DL_OK ? DL_OK : dl_err_set(err, rc, "out of memory");
}
