/* test_server_report.c: the report cut out of a result by the streaming
 * scanner (checked against cJSON on the whole document), and the SVG
 * picture (checked for well-formed XML by a small independent checker,
 * and for its parts: panels, overlaid bars, axes, legend). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "buf.h"
#include "report.h"
#include "svg.h"
#include "testhelp.h"

/* The oracle: the document through cJSON minus the big members. */
static int same_as_oracle(const char *doc, const char *scanned,
                          const char *const *drop, int ndrop)
{
    cJSON *a = cJSON_Parse(doc), *b = cJSON_Parse(scanned);
    for (int i = 0; i < ndrop; i++)
        cJSON_DeleteItemFromObjectCaseSensitive(a, drop[i]);
    int same = a != NULL && b != NULL && cJSON_Compare(a, b, 1);
    cJSON_Delete(a);
    cJSON_Delete(b);
    return same;
}

static int scan_text(const char *doc, size_t max, dls_buf *out)
{
    FILE *f = fmemopen((void *)doc, strlen(doc), "r");
    if (f == NULL)
        return DL_EIO;
    int rc = dls_report_scan(f, max, out, NULL);
    fclose(f);
    return rc;
}

#define BIG "0123456789012345678901234567890123456789"

static void test_scan(void)
{
    const char *doc =
        "{\"points\": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],"
        "\"tetrahedra\":[[0,1,2,3]] , \"offsets\" : [[[0,0,0]]],\n"
        "\"periodic\":false,\"box\":[1,1,1],\"s\":\"a } ] \\\" { [ \\\\\","
        "\"quality\": {\"before\": {\"tets\": 1, \"histograms\": "
        "{\"min_dihedral\": {\"bin_width\": 1, \"lo\": 0, \"counts\": [0,1]}}"
        "}, \"after\": {}},\"n\":-1.5e-3,\"t\":true,\"z\":null,"
        "\"big\":\"" BIG BIG BIG BIG BIG BIG BIG BIG "\"}";
    dls_buf out;
    dls_buf_init(&out);
    CHECK(scan_text(doc, 200, &out) == DL_OK, "scan");
    const char *drop[] = { "points", "tetrahedra", "offsets", "big" };
    CHECK(out.data && same_as_oracle(doc, out.data, drop, 4),
          "matches cJSON minus big members: %s", out.data);
    dls_buf_free(&out);
    CHECK(scan_text(doc, 1 << 20, &out) == DL_OK, "scan, large limit");
    CHECK(out.data && same_as_oracle(doc, out.data, drop, 3),
          "'big' kept under a large limit");
    dls_buf_free(&out);
    const char *bad[] = { "", "[1,2]", "{\"a\": [1,2}", "{\"a\" 1}",
                          "{\"a\": \"x", "{\"a\": 1", "{\"a\": 1,}" };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        dls_buf_init(&out);
        CHECK(scan_text(bad[i], 1 << 20, &out) != DL_OK, "refused: '%s'",
              bad[i]);
        dls_buf_free(&out);
    }
    CHECK(scan_text("{}", 10, &out) == DL_OK && same_as_oracle("{}",
          out.data, NULL, 0), "empty object");
    dls_buf_free(&out);
}

/* Well-formedness: balanced tags, quoted attributes, no raw '<' or stray
 * '&' in text. Enough for what svg.c writes. */
static int xml_ok(const char *s, char *why, size_t n)
{
    const char *stack[256];
    size_t lens[256];
    int depth = 0, roots = 0;
    while (*s) {
        if (*s == '&') {
            const char *semi = strchr(s, ';');
            if (!semi || semi - s > 6)
                return snprintf(why, n, "stray &"), 0;
            s = semi + 1;
            continue;
        }
        if (*s != '<') {
            s++;
            continue;
        }
        if (s[1] == '?') {
            s = strstr(s, "?>");
            if (!s)
                return snprintf(why, n, "unclosed <?"), 0;
            s += 2;
            continue;
        }
        const char *end = strchr(s, '>');
        if (!end)
            return snprintf(why, n, "unclosed tag"), 0;
        for (const char *q = s + 1; q < end; q++)
            if (*q == '<')
                return snprintf(why, n, "< in tag"), 0;
        if (s[1] == '/') {
            size_t l = strcspn(s + 2, " >");
            if (depth == 0 || l != lens[depth - 1] ||
                strncmp(stack[depth - 1], s + 2, l) != 0)
                return snprintf(why, n, "mismatched </%.*s>", (int)l, s + 2),
                       0;
            depth--;
        } else if (end[-1] != '/') {
            if (depth == 256)
                return snprintf(why, n, "too deep"), 0;
            stack[depth] = s + 1;
            lens[depth++] = strcspn(s + 1, " >/");
            roots += depth == 1;
        } else {
            roots += depth == 0;
        }
        int quotes = 0;
        for (const char *q = s; q < end; q++)
            quotes += *q == '"';
        if (quotes % 2)
            return snprintf(why, n, "unbalanced quotes"), 0;
        s = end + 1;
    }
    if (depth != 0 || roots != 1)
        return snprintf(why, n, "depth %d, %d roots", depth, roots), 0;
    return 1;
}

static int count(const char *s, const char *what)
{
    int n = 0;
    for (const char *p = strstr(s, what); p; p = strstr(p + 1, what))
        n++;
    return n;
}

static void test_svg(void)
{
    int64_t before[90] = { 0 }, after[90] = { 0 };
    for (int i = 0; i < 90; i++) {
        before[i] = i < 60 ? 5 + i : 0;
        after[i] = i >= 18 && i < 70 ? 100 - i : 0;
    }
    dls_hist h[2] = {
        { "Minimum dihedral <angle> & co", "degrees", 0, 1, 90, before,
          after },
        { "Empty", "x", 0, 0.1, 0, NULL, NULL },
    };
    dls_buf b;
    dls_buf_init(&b);
    dls_svg_report(&b, "title \"quoted\"", "sub & title", h, 2);
    char why[64] = "";
    CHECK(dls_buf_ok(&b) == DL_OK && xml_ok(b.data, why, sizeof why),
          "well-formed: %s", why);
    CHECK(strstr(b.data, "<svg xmlns=\"http://www.w3.org/2000/svg\"") != NULL,
          "svg root");
    CHECK(strstr(b.data, "&lt;angle&gt; &amp; co") != NULL, "escaped title");
    CHECK(count(b.data, "<g class=\"before\"") == 1 &&
          count(b.data, "<g class=\"after\"") == 1, "two overlaid series");
    CHECK(count(b.data, "<rect x=") >= 60 + 52, "a bar per non-empty bin");
    CHECK(strstr(b.data, ">degrees</text>") != NULL, "x label");
    CHECK(strstr(b.data, ">tetrahedra</text>") != NULL, "y label");
    CHECK(strstr(b.data, "before (original points)") != NULL &&
          strstr(b.data, "after (moved points)") != NULL, "legend");
    CHECK(strstr(b.data, ">no data</text>") != NULL, "empty panel says so");
    dls_buf_free(&b);
    CHECK(dls_svg_tick_step(90, 9) == 10, "ticks 90/9");
    CHECK(dls_svg_tick_step(1, 5) == 0.2, "ticks 1/5");
    CHECK(dls_svg_tick_step(733, 4) == 200, "ticks 733/4");
    CHECK(dls_svg_tick_step(0, 4) == 1, "degenerate range");
}

static void test_report_svg(void)
{
    const char *rep =
        "{\"quality\": {\"before\": {\"tets\": 10, \"min_dihedral\": {\"min\":"
        " 1.5}, \"histograms\": {\"min_dihedral\": {\"bin_width\": 1, \"lo\":"
        " 0, \"counts\": [1,2,3]}, \"sigma_normalized\": {\"bin_width\": 0.02,"
        " \"lo\": 0, \"counts\": [4]}, \"radius_edge\": {\"bin_width\": 0.1,"
        " \"lo\": 0, \"counts\": [0,5]}}}, \"after\": {\"tets\": 9, "
        "\"histograms\": {\"min_dihedral\": {\"bin_width\": 1, \"lo\": 0, "
        "\"counts\": [0,0,9]}}}}, \"max_impact_used\": 0.125}";
    dls_buf b;
    dls_buf_init(&b);
    char why[64] = "";
    CHECK(dls_report_svg(rep, strlen(rep), "abc", &b, NULL) == DL_OK,
          "svg from a report");
    CHECK(b.data && xml_ok(b.data, why, sizeof why), "well-formed: %s", why);
    CHECK(b.data && strstr(b.data, "job abc") && strstr(b.data, "1.50 deg")
          && strstr(b.data, "0.1250"), "title and subtitle figures");
    dls_buf_free(&b);
    CHECK(dls_report_svg("{}", 2, "abc", &b, NULL) == DL_EINPUT,
          "no quality: refused");
    dls_buf_free(&b);
}

int main(void)
{
    test_scan();
    test_svg();
    test_report_svg();
    TEST_REPORT("test_server_report");
}
