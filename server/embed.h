/* embed.h: documents compiled into the binary. The definition of
 * dls_openapi_embedded comes from a file the build may generate from
 * api/openapi.yaml; a build without it leaves this weak reference NULL,
 * and the daemon then serves the file named by --openapi (default
 * api/openapi.yaml, relative to the working directory). */
#ifndef DLS_EMBED_H
#define DLS_EMBED_H

#include <stddef.h>

/* The OpenAPI document and its length in *len; static storage.
 * [fails: none] */
const char *dls_openapi_embedded(size_t *len) __attribute__((weak));

#endif
