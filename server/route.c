/* route.c: see route.h. */
#include "route.h"

#include <stdio.h>
#include <string.h>

/* Does path match pattern? Captures the {id} segment. */
static int match_path(const char *pattern, const char *path, char *id,
                      size_t idsize)
{
    const char *p = pattern, *s = path;
    id[0] = '\0';
    while (*p && *s) {
        if (strncmp(p, "{id}", 4) == 0) {
            size_t n = strcspn(s, "/");
            if (n == 0 || n >= idsize)
                return 0;
            memcpy(id, s, n);
            id[n] = '\0';
            p += 4;
            s += n;
            continue;
        }
        if (*p != *s)
            return 0;
        p++;
        s++;
    }
    return *p == '\0' && *s == '\0';
}

static int method_ok(const char *route_method, const char *method)
{
    return strcmp(route_method, method) == 0 ||
           (strcmp(route_method, "GET") == 0 && strcmp(method, "HEAD") == 0);
}

static void allow_add(char *allow, size_t size, const char *m)
{
    size_t len = strlen(allow);
    snprintf(allow + len, size - len, "%s%s", len ? ", " : "", m);
}

int dls_route_match(const dls_route *table, int n, const char *method,
                    const char *path, char *id, size_t idsize, char *allow,
                    size_t allowsize)
{
    char scratch[128];
    int path_known = 0;
    if (allowsize > 0)
        allow[0] = '\0';
    for (int i = 0; i < n; i++) {
        if (!match_path(table[i].pattern, path, scratch, sizeof scratch) ||
            strlen(scratch) >= idsize)
            continue;
        if (method_ok(table[i].method, method)) {
            snprintf(id, idsize, "%s", scratch);
            return i;
        }
        path_known = 1;
    }
    if (!path_known)
        return DLS_ROUTE_NONE;
    for (int i = 0; i < n; i++) {
        if (!match_path(table[i].pattern, path, scratch, sizeof scratch))
            continue;
        allow_add(allow, allowsize, table[i].method);
        if (strcmp(table[i].method, "GET") == 0)
            allow_add(allow, allowsize, "HEAD");
    }
    return DLS_ROUTE_METHOD;
}
