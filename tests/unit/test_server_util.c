/* test_server_util.c: the pure pieces of the server: job ids, routing,
 * problem documents and the reading of CLI error lines, flag parsing,
 * progress lines, exit classification, the byte buffer. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>

#include "buf.h"
#include "config.h"
#include "jobid.h"
#include "problem.h"
#include "proc.h"
#include "route.h"
#include "testhelp.h"

static void test_ids(void)
{
    char a[DLS_ID_LEN + 1], b[DLS_ID_LEN + 1];
    CHECK(dls_id_new(a, NULL) == DL_OK, "id_new");
    CHECK(dls_id_new(b, NULL) == DL_OK, "id_new");
    CHECK(strlen(a) == 32 && dls_id_valid(a), "fresh id valid: %s", a);
    CHECK(strcmp(a, b) != 0, "two ids differ");
    /* 128 random bits: over 64 ids every hex digit shows up. */
    int seen[16] = { 0 };
    for (int i = 0; i < 64; i++) {
        dls_id_new(a, NULL);
        for (int k = 0; k < 32; k++)
            seen[a[k] <= '9' ? a[k] - '0' : a[k] - 'a' + 10] = 1;
    }
    int all = 1;
    for (int k = 0; k < 16; k++)
        all &= seen[k];
    CHECK(all, "every hex digit appears");
    const char *bad[] = {
        "", "0123", "0123456789abcdef0123456789abcde",
        "0123456789abcdef0123456789abcdef0", "0123456789ABCDEF0123456789abcdef",
        "../../../../etc/passwd/0123456789", "0123456789abcdef0123456789abcde/",
        "0123456789abcdef0123456789abcde.", "0123456789abcdeg0123456789abcdef",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        CHECK(!dls_id_valid(bad[i]), "invalid id accepted: '%s'", bad[i]);
    CHECK(!dls_id_valid(NULL), "NULL id");
    CHECK(dls_id_valid("0123456789abcdef0123456789abcdef"), "good id");
}

static int h1(struct dls_http_req *r) { (void)r; return 1; }

static const dls_route table[] = {
    { "GET", "/healthz", h1, 0 },
    { "GET", "/v1/jobs", h1, 0 },
    { "POST", "/v1/jobs", h1, 1 },
    { "GET", "/v1/jobs/{id}", h1, 0 },
    { "DELETE", "/v1/jobs/{id}", h1, 0 },
    { "GET", "/v1/jobs/{id}/report.svg", h1, 0 },
};
#define NT (int)(sizeof table / sizeof table[0])

static void test_routes(void)
{
    char id[40], allow[64];
    CHECK(dls_route_match(table, NT, "GET", "/healthz", id, sizeof id, allow,
                          sizeof allow) == 0, "healthz");
    CHECK(dls_route_match(table, NT, "HEAD", "/healthz", id, sizeof id,
                          allow, sizeof allow) == 0, "HEAD answers as GET");
    CHECK(dls_route_match(table, NT, "POST", "/v1/jobs", id, sizeof id,
                          allow, sizeof allow) == 2, "POST jobs");
    int r = dls_route_match(table, NT, "GET", "/v1/jobs/abc", id, sizeof id,
                            allow, sizeof allow);
    CHECK(r == 3 && strcmp(id, "abc") == 0, "id captured: %d %s", r, id);
    r = dls_route_match(table, NT, "GET", "/v1/jobs/abc/report.svg", id,
                        sizeof id, allow, sizeof allow);
    CHECK(r == 5 && strcmp(id, "abc") == 0, "report.svg: %d", r);
    r = dls_route_match(table, NT, "PUT", "/v1/jobs", id, sizeof id, allow,
                        sizeof allow);
    CHECK(r == DLS_ROUTE_METHOD && strcmp(allow, "GET, HEAD, POST") == 0,
          "405 allow '%s'", allow);
    r = dls_route_match(table, NT, "POST", "/v1/jobs/x", id, sizeof id,
                        allow, sizeof allow);
    CHECK(r == DLS_ROUTE_METHOD && strcmp(allow, "GET, HEAD, DELETE") == 0,
          "405 allow '%s'", allow);
    const char *none[] = { "/", "/v1", "/v1/jobs/", "/v1/jobs//report.svg",
                           "/v1/jobs/a/b", "/healthz/", "/v1/jobsx",
                           "/v1/jobs/a/report.svgx" };
    for (size_t i = 0; i < sizeof none / sizeof none[0]; i++)
        CHECK(dls_route_match(table, NT, "GET", none[i], id, sizeof id,
                              allow, sizeof allow) == DLS_ROUTE_NONE,
              "no route for %s", none[i]);
    char small[4];
    CHECK(dls_route_match(table, NT, "GET", "/v1/jobs/abcdef", small,
                          sizeof small, allow, sizeof allow) ==
          DLS_ROUTE_NONE, "over-long id does not match");
}

static void test_problem(void)
{
    dls_problem p;
    dls_problem_set(&p, DLS_P_INVALID_INPUT, "points[%d][%d] = nan", 17, 2);
    p.instance = "/v1/jobs";
    dls_buf b;
    dls_buf_init(&b);
    dls_problem_json(&b, &p);
    CHECK(dls_buf_ok(&b) == DL_OK, "json built");
    CHECK(strstr(b.data, "\"status\": 422") != NULL, "%s", b.data);
    CHECK(strstr(b.data, "\"type\": \"urn:desliver:problem:invalid-input\"")
          != NULL, "%s", b.data);
    CHECK(strstr(b.data, "\"instance\": \"/v1/jobs\"") != NULL, "%s", b.data);
    CHECK(strstr(b.data, "\"title\": ") != NULL, "%s", b.data);
    CHECK(strstr(b.data, "offset") == NULL, "no offset when unknown");
    dls_buf_free(&b);
    for (int k = 0; k < DLS_P_N; k++) {
        CHECK(dls_problem_kind(dls_problem_slug(k)) == k, "slug round trip");
        int s = dls_problem_status(k);
        CHECK(s >= 400 && s < 600, "status %d of %s", s, dls_problem_slug(k));
    }
    dls_problem_set(&p, DLS_P_BAD_REQUEST, "quote \" backslash \\ nl \n x");
    dls_buf_init(&b);
    dls_problem_json(&b, &p);
    CHECK(strstr(b.data, "quote \\\" backslash \\\\ nl \\n x") != NULL,
          "escaped: %s", b.data);
    dls_buf_free(&b);
}

static void test_cli_lines(void)
{
    dls_problem p;
    int st;
    dls_problem_from_cli("desliver: /s/tmp/up: malformed JSON at byte 1234: "
                         "expected ','", "/s/tmp/up", &st, &p);
    CHECK(st == 0 && strcmp(p.detail, "malformed JSON at byte 1234: expected"
                            " ','") == 0, "detail '%s'", p.detail);
    CHECK(p.offset == 1234, "offset %lld", p.offset);
    CHECK(dls_cli_status_guess(p.detail) == 400, "syntax -> 400");
    dls_problem_from_cli("desliver: f.json: 422: points[17][2] = nan: not a "
                         "finite number\n", "f.json", &st, &p);
    CHECK(st == 422 && strcmp(p.path, "points[17][2]") == 0, "%d '%s'", st,
          p.path);
    CHECK(strncmp(p.detail, "points[17]", 10) == 0, "'%s'", p.detail);
    dls_problem_from_cli("desliver: other/file: 400: byte 7: bad", NULL, &st,
                         &p);
    CHECK(st == 400 && p.offset == 7, "%d %lld", st, p.offset);
    dls_problem_from_cli("desliver: x: options.seed: expected a number",
                         "x", &st, &p);
    CHECK(st == 0 && strcmp(p.path, "options.seed") == 0, "'%s'", p.path);
    CHECK(dls_cli_status_guess(p.detail) == 422, "shape -> 422");
    dls_problem_from_cli("desliver: x: fewer than 4 points", "x", &st, &p);
    CHECK(p.path[0] == '\0', "prose is no path: '%s'", p.path);
    dls_problem_from_cli("desliver: /sp/jobs/a/result.tmp.json: write failed:"
                         " No space left on device", "/in.json", &st, &p);
    CHECK(strncmp(p.detail, "write failed", 12) == 0, "path hidden: '%s'",
          p.detail);
    CHECK(dls_cli_status_guess(p.detail) == 500, "io -> 500");
    CHECK(dls_cli_status_guess("out of memory") == 500, "oom -> 500");
    char line[64];
    dls_cli_first_error("noise\ndesliver: a: first\ndesliver: a: second\n",
                        line, sizeof line);
    CHECK(strcmp(line, "desliver: a: first") == 0, "first '%s'", line);
    dls_cli_last_error("desliver: a: first\ndesliver: a: second\ntrailer\n",
                       line, sizeof line);
    CHECK(strcmp(line, "desliver: a: second") == 0, "last '%s'", line);
    dls_cli_last_error("plain\n\n", line, sizeof line);
    CHECK(strcmp(line, "plain") == 0, "last plain '%s'", line);
    dls_cli_first_error("", line, sizeof line);
    CHECK(line[0] == '\0', "empty");
}

/* dls_config_parse takes argv as main gets it: mutable strings. */
static int parse(dls_config *c, int argc, const char *const *src,
                 dl_err *err)
{
    static char store[32][64];   /* the config points into argv */
    char *argv[32];
    for (int i = 0; i < argc; i++) {
        snprintf(store[i], sizeof store[i], "%s", src[i]);
        argv[i] = store[i];
    }
    return dls_config_parse(c, argc, argv, err);
}

static void test_config(void)
{
    dls_config c;
    dl_err err = { 0 };
    dls_config_default(&c);
    CHECK(strcmp(c.listen_host, "127.0.0.1") == 0 && c.listen_port == 8080,
          "loopback by default");
    const char *argv[] = { "serve", "--listen", "[::1]:0", "--workers", "3",
                     "--max-body", "2M", "--job-memory-limit", "1G",
                     "--queue", "7", "--job-time-limit", "2.5", "--spool",
                     "/tmp/x", "--verbose" };
    int rc = parse(&c, 16, argv, &err);
    CHECK(rc == DL_OK, "parse: %s", err.msg);
    CHECK(strcmp(c.listen_host, "::1") == 0 && c.listen_port == 0, "v6 %s",
          c.listen_host);
    CHECK(c.workers == 3 && c.max_body == 2u << 20 && c.queue == 7,
          "values");
    CHECK(c.job_memory_limit == (uint64_t)1 << 30, "1G");
    CHECK(fabs(c.job_time_limit - 2.5) < 1e-12 && c.verbose, "time, verbose");
    CHECK(c.threads_per_job >= 1 && c.helpers >= 2, "derived");
    const char *bad1[] = { "serve", "--workers", "0" };
    const char *bad2[] = { "serve", "--frobnicate" };
    const char *bad3[] = { "serve", "--tls-cert", "c.pem" };
    const char *bad4[] = { "serve", "--listen", "localhost" };
    const char *bad5[] = { "serve", "--queue" };
    const char *help[] = { "serve", "--help" };
    dls_config_default(&c);
    CHECK(parse(&c, 3, bad1, NULL) == DL_EINPUT, "workers 0");
    CHECK(parse(&c, 2, bad2, NULL) == DL_EINPUT, "unknown");
    CHECK(parse(&c, 3, bad3, NULL) == DL_EINPUT, "cert w/o key");
    CHECK(parse(&c, 3, bad4, NULL) == DL_EINPUT, "no port");
    CHECK(parse(&c, 2, bad5, NULL) == DL_EINPUT, "no value");
    CHECK(parse(&c, 2, help, NULL) == 1, "help");
    uint64_t v;
    CHECK(dls_parse_size("64K", &v) == DL_OK && v == 65536, "64K");
    CHECK(dls_parse_size("12", &v) == DL_OK && v == 12, "12");
    CHECK(dls_parse_size("-1", &v) != DL_OK, "-1");
    CHECK(dls_parse_size("1T", &v) != DL_OK, "1T");
    CHECK(dls_parse_size("99999999999999999999", &v) != DL_OK, "overflow");
    char host[64];
    int port;
    CHECK(dls_parse_listen(":9000", host, sizeof host, &port) == DL_OK &&
          strcmp(host, "0.0.0.0") == 0 && port == 9000, "any");
    CHECK(dls_parse_listen("1.2.3.4:70000", host, sizeof host, &port) !=
          DL_OK, "port range");
}

static void test_progress_and_exits(void)
{
    char phase[24], detail[256];
    double f;
    CHECK(dls_parse_progress("progress repair 0.2500", phase, sizeof phase,
                             &f) == 1 && strcmp(phase, "repair") == 0 &&
          fabs(f - 0.25) < 1e-12, "progress");
    CHECK(dls_parse_progress("progress repair 2", phase, sizeof phase, &f)
          == 1 && f == 1, "clamped");
    CHECK(!dls_parse_progress("progress repair", phase, sizeof phase, &f),
          "no fraction");
    CHECK(!dls_parse_progress("progress  0.5", phase, sizeof phase, &f),
          "no phase");
    CHECK(!dls_parse_progress("progres x 0.5", phase, sizeof phase, &f),
          "keyword");
    CHECK(!dls_parse_progress("progress x 0.5x", phase, sizeof phase, &f),
          "trailing junk");
    dls_exit e = { 0, 0, 30, 0, 1000, "" };
    CHECK(dls_describe_exit(&e, detail, sizeof detail) == DLS_END_OK, "ok");
    e.wstatus = SIGSEGV;  /* as waitpid encodes a death by signal */
    CHECK(WIFSIGNALED(e.wstatus), "encoding");
    CHECK(dls_describe_exit(&e, detail, sizeof detail) == DLS_END_SIGNAL &&
          strcmp(detail, "worker killed by signal 11 (SIGSEGV)") == 0, "%s",
          detail);
    e.killed_for_time = 1;
    CHECK(dls_describe_exit(&e, detail, sizeof detail) == DLS_END_TIME &&
          strcmp(detail, "time limit of 30 s exceeded") == 0, "%s", detail);
    e.killed_for_time = 0;
    e.wstatus = SIGABRT;
    e.mem_limit = 1 << 20;
    e.maxrss_kb = 900;
    CHECK(dls_describe_exit(&e, detail, sizeof detail) == DLS_END_MEMORY,
          "abort near the limit: %s", detail);
    e.wstatus = 1 << 8;
    e.last_line = "desliver: in.json: out of memory";
    e.maxrss_kb = 1;
    CHECK(dls_describe_exit(&e, detail, sizeof detail) == DLS_END_MEMORY,
          "oom exit: %s", detail);
    e.mem_limit = 0;
    CHECK(dls_describe_exit(&e, detail, sizeof detail) == DLS_END_EXIT &&
          strstr(detail, "status 1") != NULL, "%s", detail);
    char sb[16];
    CHECK(strcmp(dls_signal_name(SIGKILL, sb, sizeof sb), "SIGKILL") == 0,
          "SIGKILL");
    CHECK(strcmp(dls_signal_name(99, sb, sizeof sb), "signal 99") == 0, "99");
}

static void test_buf(void)
{
    dls_buf b;
    dls_buf_init(&b);
    for (int i = 0; i < 1000; i++)
        dls_buf_printf(&b, "%d,", i);
    CHECK(dls_buf_ok(&b) == DL_OK && b.len > 2000 &&
          strncmp(b.data, "0,1,2,", 6) == 0, "grows");
    dls_buf_free(&b);
    char big[600];
    memset(big, 'x', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    dls_buf_printf(&b, "[%s]", big);
    CHECK(b.len == 601 && b.data[600] == ']', "long printf %zu", b.len);
    dls_buf_free(&b);
    dls_buf_xml(&b, "a<b>&\"c'\x01");
    CHECK(strcmp(b.data, "a&lt;b&gt;&amp;&quot;c&apos;") == 0, "%s", b.data);
    dls_buf_free(&b);
    dls_buf_json_str(&b, "\x01\t");
    CHECK(strcmp(b.data, "\"\\u0001\\t\"") == 0, "%s", b.data);
    size_t n;
    char *s = dls_buf_steal(&b, &n);
    CHECK(s != NULL && n == 10 && b.data == NULL, "steal");
    free(s);
    s = dls_buf_steal(&b, &n);
    CHECK(s != NULL && n == 0 && s[0] == '\0', "steal empty");
    free(s);
}

int main(void)
{
    test_ids();
    test_routes();
    test_problem();
    test_cli_lines();
    test_config();
    test_progress_and_exits();
    test_buf();
    TEST_REPORT("test_server_util");
}
