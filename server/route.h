/* route.h: the routing table's types and its matcher. Routes live in one
 * static table (method, path pattern, handler, body limit) in http.c;
 * dispatch first matches the path, so that a known path with a wrong
 * method gets 405 with the Allow header and an unknown one 404. A pattern
 * segment "{id}" matches one non-empty path segment and captures it. */
#ifndef DLS_ROUTE_H
#define DLS_ROUTE_H

#include <stddef.h>

struct dls_http_req;

/* A handler answers (queues a response or suspends); MHD_YES/MHD_NO. */
typedef int (*dls_handler)(struct dls_http_req *r);

typedef struct dls_route {
    const char *method;   /* "GET" (also answers HEAD), "POST", "DELETE" */
    const char *pattern;  /* e.g. "/v1/jobs/{id}/result" */
    dls_handler handler;
    int takes_body;       /* 1: a body up to --max-body; 0: none */
} dls_route;

enum { DLS_ROUTE_NONE = -1, DLS_ROUTE_METHOD = -2 };

/* Finds the route for method and path (no query string). Returns its
 * index, DLS_ROUTE_NONE (404) or DLS_ROUTE_METHOD (405; allow gets the
 * methods of the path, e.g. "GET, HEAD, DELETE"). The {id} segment goes to
 * id ("" when the pattern has none); a segment longer than idsize - 1
 * does not match. [fails: none] */
int dls_route_match(const dls_route *table, int n, const char *method,
                    const char *path, char *id, size_t idsize, char *allow,
                    size_t allowsize);

#endif
