/* err.h: the one error convention of desliver.
 * Every fallible function returns int: DL_OK (0) or a negative DL_E* code,
 * and takes an optional last argument dl_err *err (may be NULL) that receives
 * a message naming what was wrong and where. Only the first error is kept. */
#ifndef DL_ERR_H
#define DL_ERR_H

enum {
    DL_OK = 0,
    DL_ENOMEM = -1,    /* an allocation failed */
    DL_EINPUT = -2,    /* the caller's data is malformed (shape, numbers) */
    DL_EGEOM = -3,     /* the data is well formed but geometrically unusable */
    DL_ERANGE = -4,    /* a size limit was exceeded (e.g. 2^29 tetrahedra) */
    DL_ECANCEL = -5,   /* the progress callback asked to stop */
    DL_EINTERNAL = -6, /* an invariant broke: a bug in desliver */
    DL_EIO = -7        /* reading or writing a file failed */
};

#define DL_ERR_MSG 256

typedef struct dl_err {
    int code;              /* DL_OK until the first error */
    char msg[DL_ERR_MSG];  /* human-readable, NUL-terminated */
} dl_err;

/* Records code and a printf-style message in err (if err is non-NULL and
 * holds no error yet). Returns code, so callers can `return dl_err_set(...)`.
 * [fails: none] */
int dl_err_set(dl_err *err, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Static text for a code ("out of memory", ...). [fails: none] */
const char *dl_strerror(int code);

#endif
