/* buf.c: see buf.h. Capacity doubles, so appends are amortised O(1). */
#include "buf.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "err.h"

void dls_buf_init(dls_buf *b)
{
    b->data = NULL;
    b->len = 0;
    b->cap = 0;
    b->oom = 0;
}

void dls_buf_free(dls_buf *b)
{
    if (b == NULL)
        return;
    free(b->data);
    dls_buf_init(b);
}

/* Makes room for n more bytes plus the NUL. */
static int reserve(dls_buf *b, size_t n)
{
    if (b->oom)
        return 0;
    if (b->len + n + 1 <= b->cap)
        return 1;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + n + 1) {
        if (cap > ((size_t)-1) / 2) {
            b->oom = 1;
            return 0;
        }
        cap *= 2;
    }
    char *p = realloc(b->data, cap);
    if (p == NULL) {
        b->oom = 1;
        return 0;
    }
    b->data = p;
    b->cap = cap;
    return 1;
}

void dls_buf_add(dls_buf *b, const char *s, size_t n)
{
    if (!reserve(b, n))
        return;
    memcpy(b->data + b->len, s, n);
    b->len += n;
    b->data[b->len] = '\0';
}

void dls_buf_puts(dls_buf *b, const char *s)
{
    dls_buf_add(b, s, strlen(s));
}

void dls_buf_printf(dls_buf *b, const char *fmt, ...)
{
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->oom = 1;
        return;
    }
    if ((size_t)n < sizeof small) {
        dls_buf_add(b, small, (size_t)n);
        return;
    }
    if (!reserve(b, (size_t)n))
        return;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

void dls_buf_json_str(dls_buf *b, const char *s)
{
    dls_buf_add(b, "\"", 1);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\') {
            char esc[2] = { '\\', (char)*p };
            dls_buf_add(b, esc, 2);
        } else if (*p == '\n') {
            dls_buf_add(b, "\\n", 2);
        } else if (*p == '\t') {
            dls_buf_add(b, "\\t", 2);
        } else if (*p < 0x20 || *p == 0x7f) {
            dls_buf_printf(b, "\\u%04x", *p);
        } else {
            dls_buf_add(b, (const char *)p, 1);
        }
    }
    dls_buf_add(b, "\"", 1);
}

void dls_buf_xml(dls_buf *b, const char *s)
{
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        switch (*p) {
        case '&': dls_buf_puts(b, "&amp;"); break;
        case '<': dls_buf_puts(b, "&lt;"); break;
        case '>': dls_buf_puts(b, "&gt;"); break;
        case '"': dls_buf_puts(b, "&quot;"); break;
        case '\'': dls_buf_puts(b, "&apos;"); break;
        default:
            if (*p >= 0x20 || *p == '\t' || *p == '\n')
                dls_buf_add(b, (const char *)p, 1);
        }
    }
}

int dls_buf_ok(const dls_buf *b)
{
    return b->oom ? DL_ENOMEM : DL_OK;
}

char *dls_buf_steal(dls_buf *b, size_t *len)
{
    if (b->oom) {
        dls_buf_free(b);
        return NULL;
    }
    if (b->data == NULL && !reserve(b, 0))
        return NULL;
    if (b->len == 0)
        b->data[0] = '\0';
    char *p = b->data;
    if (len)
        *len = b->len;
    dls_buf_init(b);
    return p;
}
