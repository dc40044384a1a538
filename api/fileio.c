/* fileio.c: see fileio.h. */
#include "fileio.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Reads f to its end into a growing buffer, starting at hint bytes. */
static int slurp(FILE *f, size_t hint, char **buf, size_t *len, dl_err *err)
{
    size_t cap = hint + 1 > 65536 ? hint + 1 : 65536, n = 0;
    char *b = malloc(cap + 1);
    if (b == NULL)
        return dl_err_set(err, DL_ENOMEM, "out of memory reading the file");
    for (;;) {
        if (n == cap) {
            char *nb = realloc(b, 2 * cap + 1);
            if (nb == NULL) {
                free(b);
                return dl_err_set(err, DL_ENOMEM,
                                  "out of memory reading the file");
            }
            b = nb;
            cap *= 2;
        }
        size_t got = fread(b + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        int e = errno;
        free(b);
        return dl_err_set(err, DL_EIO, "read failed: %s", strerror(e));
    }
    b[n] = '\0';
    *buf = b;
    *len = n;
    return DL_OK;
}

int dlj_read_all(const char *path, char **buf, size_t *len, dl_err *err)
{
    *buf = NULL;
    *len = 0;
    if (strcmp(path, "-") == 0)
        return slurp(stdin, 0, buf, len, err);
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return dl_err_set(err, DL_EIO, "cannot open: %s", strerror(errno));
    struct stat st;
    size_t hint = 0;
    if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode))
        hint = (size_t)st.st_size;
    else if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return dl_err_set(err, DL_EIO, "cannot read: is a directory");
    }
    int rc = slurp(f, hint, buf, len, err);
    fclose(f);
    return rc;
}

int dlj_check_write(FILE *f, dl_err *err)
{
    if (fflush(f) != 0 || ferror(f))
        return dl_err_set(err, DL_EIO, "write failed: %s", strerror(errno));
    return DL_OK;
}
