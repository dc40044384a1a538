/* check_internal.h: helpers shared by check.c and check_grid.c only. */
#ifndef DL_ORACLE_CHECK_INTERNAL_H
#define DL_ORACLE_CHECK_INTERNAL_H

#include "check.h"

/* Writes the printf-style message into msg (CHK_MSG bytes) when msg is
 * non-NULL and *count is 0 (first violation), then increments *count. */
void chk_note_(char *msg, long *count, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
