/* spool.c: see spool.h. All descriptors are opened O_CLOEXEC so that the
 * worker processes forked by the pool inherit none of them. */
#include "spool.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int dls_path(char *buf, size_t size, dl_err *err, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, size, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= size)
        return dl_err_set(err, DL_ERANGE, "path too long (%d bytes)", n);
    return DL_OK;
}

int dls_spool_fsync(const char *path, dl_err *err)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return dl_err_set(err, DL_EIO, "%s: %s", path, strerror(errno));
    int rc = fsync(fd);
    int e = errno;
    close(fd);
    /* Some file systems refuse fsync on directories: nothing to do then. */
    if (rc != 0 && e != EINVAL && e != EROFS)
        return dl_err_set(err, DL_EIO, "fsync %s: %s", path, strerror(e));
    return DL_OK;
}

static int write_all(int fd, const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, p, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            return -1;
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

int dls_spool_write(const char *dir, const char *name, const void *data,
                    size_t len, int sync, dl_err *err)
{
    char tmp[PATH_MAX], dst[PATH_MAX];
    int rc = dls_path(tmp, sizeof tmp, err, "%s/.%s.XXXXXX", dir, name);
    if (rc == DL_OK)
        rc = dls_path(dst, sizeof dst, err, "%s/%s", dir, name);
    if (rc != DL_OK)
        return rc;
    int fd = mkostemp(tmp, O_CLOEXEC);
    if (fd < 0)
        return dl_err_set(err, DL_EIO, "%s: %s", tmp, strerror(errno));
    if (write_all(fd, data, len) != 0 ||
        (sync != DLS_SYNC_NONE && fsync(fd) != 0)) {
        int e = errno;
        close(fd);
        unlink(tmp);
        return dl_err_set(err, DL_EIO, "%s: %s", tmp, strerror(e));
    }
    if (close(fd) != 0) {
        int e = errno;
        unlink(tmp);
        return dl_err_set(err, DL_EIO, "%s: %s", tmp, strerror(e));
    }
    rc = dls_spool_rename(tmp, dst, sync == DLS_SYNC_ALL, err);
    if (rc != DL_OK)
        unlink(tmp);
    return rc;
}

int dls_spool_rename(const char *from, const char *to, int sync,
                     dl_err *err)
{
    if (rename(from, to) != 0)
        return dl_err_set(err, DL_EIO, "rename %s -> %s: %s", from, to,
                          strerror(errno));
    if (!sync)
        return DL_OK;
    char dir[PATH_MAX];
    int rc = dls_path(dir, sizeof dir, err, "%s", to);
    if (rc != DL_OK)
        return rc;
    char *slash = strrchr(dir, '/');
    if (slash == NULL)
        return dls_spool_fsync(".", err);
    if (slash == dir)
        slash[1] = '\0';
    else
        *slash = '\0';
    return dls_spool_fsync(dir, err);
}

int dls_spool_mkdir(const char *path, dl_err *err)
{
    if (mkdir(path, 0700) == 0 || errno == EEXIST)
        return DL_OK;
    return dl_err_set(err, DL_EIO, "mkdir %s: %s", path, strerror(errno));
}

int dls_spool_read(const char *path, size_t max, char **data, size_t *len,
                   dl_err *err)
{
    *data = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return dl_err_set(err, DL_EIO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || (size_t)st.st_size > max) {
        close(fd);
        return dl_err_set(err, DL_ERANGE, "%s: larger than %zu bytes",
                          path, max);
    }
    size_t cap = (size_t)st.st_size + 1, n = 0;
    char *p = malloc(cap);
    if (p == NULL) {
        close(fd);
        return dl_err_set(err, DL_ENOMEM, "%s: out of memory", path);
    }
    for (;;) {
        ssize_t r = read(fd, p + n, cap - 1 - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            int e = errno;
            free(p);
            close(fd);
            return dl_err_set(err, DL_EIO, "%s: %s", path, strerror(e));
        }
        n += (size_t)r;
        if (r == 0 || n == cap - 1)
            break;
    }
    close(fd);
    p[n] = '\0';
    *data = p;
    *len = n;
    return DL_OK;
}

/* Empties the directory open as dfd, recursing depth levels further. */
static int empty_dir(int dfd, int depth)
{
    DIR *d = fdopendir(dfd);
    if (d == NULL) {
        close(dfd);
        return -1;
    }
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (unlinkat(dirfd(d), e->d_name, 0) == 0)
            continue;
        if (errno != EISDIR && errno != EPERM) {
            rc = -1;
            continue;
        }
        int sub = depth > 0 ? openat(dirfd(d), e->d_name,
                                     O_RDONLY | O_DIRECTORY | O_NOFOLLOW |
                                     O_CLOEXEC) : -1;
        if (sub < 0 || empty_dir(sub, depth - 1) != 0 ||
            unlinkat(dirfd(d), e->d_name, AT_REMOVEDIR) != 0)
            rc = -1;
    }
    closedir(d);
    return rc;
}

int dls_spool_rmtree(const char *path, dl_err *err)
{
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT)
            return DL_OK;
        return dl_err_set(err, DL_EIO, "%s: %s", path, strerror(errno));
    }
    if (empty_dir(fd, 3) != 0 || (rmdir(path) != 0 && errno != ENOENT))
        return dl_err_set(err, DL_EIO, "cannot remove %s: %s", path,
                          strerror(errno));
    return DL_OK;
}
