/* buf.h: a growable byte buffer for building responses (problem JSON,
 * metrics text, SVG). Errors are sticky: after a failed allocation every
 * later append is a no-op and dls_buf_ok() says so once, at the end, so
 * builders check a single time instead of after every append. */
#ifndef DLS_BUF_H
#define DLS_BUF_H

#include <stddef.h>

typedef struct dls_buf {
    char *data;  /* NUL-terminated when len > 0 or after dls_buf_init */
    size_t len;  /* bytes used, without the NUL */
    size_t cap;  /* bytes allocated */
    int oom;     /* 1 once an allocation failed */
} dls_buf;

/* Empty buffer, no allocation yet. [fails: none] */
void dls_buf_init(dls_buf *b);

/* Frees the bytes and re-initialises b; accepts NULL. [fails: none] */
void dls_buf_free(dls_buf *b);

/* Appends n bytes / a C string / printf output. [fails: oom (sticky)] */
void dls_buf_add(dls_buf *b, const char *s, size_t n);
void dls_buf_puts(dls_buf *b, const char *s);
void dls_buf_printf(dls_buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Appends s as a quoted JSON string (escapes quotes, backslashes and
 * control characters). [fails: oom (sticky)] */
void dls_buf_json_str(dls_buf *b, const char *s);

/* Appends s with XML's five special characters escaped; control
 * characters other than tab and newline are dropped. [fails: oom] */
void dls_buf_xml(dls_buf *b, const char *s);

/* DL_OK, or DL_ENOMEM when any append failed. [fails: none] */
int dls_buf_ok(const dls_buf *b);

/* Hands the bytes to the caller (free() them); b is left empty. Returns
 * NULL after an allocation failure. [fails: oom] */
char *dls_buf_steal(dls_buf *b, size_t *len);

#endif
