/* fileio.h: whole-file reading and checked writing for the api readers and
 * writers. Messages never include the path: callers prefix it. */
#ifndef DLJ_FILEIO_H
#define DLJ_FILEIO_H

#include <stddef.h>
#include <stdio.h>

#include "err.h"

/* Reads the file at path ("-": standard input) into a new buffer *buf of
 * *len bytes plus a terminating NUL (not counted), freed by the caller with
 * free(). [fails: oom|io] */
int dlj_read_all(const char *path, char **buf, size_t *len, dl_err *err);

/* Flushes f and reports a write error recorded on it (a full disk, a closed
 * pipe) as DL_EIO. [fails: io] */
int dlj_check_write(FILE *f, dl_err *err);

#endif
