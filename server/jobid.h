/* jobid.h: job identifiers. An id is 128 bits from the kernel's random
 * source, written as 32 lowercase hex digits: unguessable, and safe as a
 * file name once dls_id_valid() has accepted it (no '/', no '.', fixed
 * length), which every path built from a request checks first. */
#ifndef DLS_JOBID_H
#define DLS_JOBID_H

#include "err.h"

#define DLS_ID_LEN 32   /* hex digits, without the NUL */

/* Writes a fresh id and its NUL into id. [fails: io (no entropy)] */
int dls_id_new(char id[DLS_ID_LEN + 1], dl_err *err);

/* 1 when s matches ^[0-9a-f]{32}$, else 0. [fails: none] */
int dls_id_valid(const char *s);

#endif
