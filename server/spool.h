/* spool.h: the file operations behind the durable spool. Every file that a
 * restart relies on is written by write-temp + fsync + rename + fsync of
 * the directory, so after a crash a reader sees the old content or the new,
 * never a part. Paths are built by the callers from validated ids only. */
#ifndef DLS_SPOOL_H
#define DLS_SPOOL_H

#include <stddef.h>

#include "err.h"

/* snprintf into buf that fails instead of truncating. [fails: range] */
int dls_path(char *buf, size_t size, dl_err *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* How much of a write must be on disk when it returns: nothing (still
 * atomic: readers see the old or the new file), the file's bytes, or the
 * bytes and the directory entry. Writes of one directory can share the
 * directory's fsync: the last one with DLS_SYNC_ALL covers the renames
 * before it. */
enum { DLS_SYNC_NONE, DLS_SYNC_FILE, DLS_SYNC_ALL };

/* Writes len bytes as dir/name atomically, durable as sync says.
 * [fails: io] */
int dls_spool_write(const char *dir, const char *name, const void *data,
                    size_t len, int sync, dl_err *err);

/* Renames from to to (same file system); with sync, fsyncs the directory
 * of to. [fails: io] */
int dls_spool_rename(const char *from, const char *to, int sync,
                     dl_err *err);

/* fsync of a file or a directory by path. [fails: io] */
int dls_spool_fsync(const char *path, dl_err *err);

/* Creates directory path (mode 0700) unless it exists. [fails: io] */
int dls_spool_mkdir(const char *path, dl_err *err);

/* Reads a whole file of at most max bytes into *data (NUL-terminated,
 * free() it); *len excludes the NUL. A bigger file fails with DL_ERANGE,
 * a missing one with DL_EIO and errno ENOENT. [fails: oom|io|range] */
int dls_spool_read(const char *path, size_t max, char **data, size_t *len,
                   dl_err *err);

/* Removes a directory and what it holds (at most 4 levels deep, symlinks
 * removed, never followed). A missing path is not an error. [fails: io] */
int dls_spool_rmtree(const char *path, dl_err *err);

#endif
