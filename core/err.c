/* err.c: error recording; see err.h. */
#include "err.h"

#include <stdarg.h>
#include <stdio.h>

int dl_err_set(dl_err *err, int code, const char *fmt, ...)
{
    if (err == NULL || err->code != DL_OK)
        return code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    err->code = code;
    return code;
}

const char *dl_strerror(int code)
{
    switch (code) {
    case DL_OK: return "success";
    case DL_ENOMEM: return "out of memory";
    case DL_EINPUT: return "invalid input";
    case DL_EGEOM: return "degenerate or unusable geometry";
    case DL_ERANGE: return "size limit exceeded";
    case DL_ECANCEL: return "canceled";
    case DL_EINTERNAL: return "internal error";
    case DL_EIO: return "input/output error";
    default: return "unknown error";
    }
}
