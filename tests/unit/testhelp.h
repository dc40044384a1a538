/* testhelp.h: a tiny count-and-report assert header (after Redis's).
 * Each test binary ends with TEST_REPORT(), which prints
 * "<name>: N passed, N failed" and returns non-zero on any failure. */
#ifndef DL_TESTHELP_H
#define DL_TESTHELP_H

#include <stdio.h>
#include <stdlib.h>

static int test_passed_, test_failed_;

#define CHECK(cond, ...) do {                                              \
    if (cond) { test_passed_++; }                                          \
    else {                                                                 \
        test_failed_++;                                                    \
        fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);   \
        fprintf(stderr, __VA_ARGS__);                                      \
        fputc('\n', stderr);                                               \
    }                                                                      \
} while (0)

/* Fast mode (DL_TEST_FAST=1) lets heavy suites shrink their sizes during
 * development; `make test` never sets it. */
static inline int test_fast(void)
{
    const char *s = getenv("DL_TEST_FAST");
    return s != NULL && s[0] == '1';
}

#define TEST_REPORT(name) do {                                             \
    printf("%s: %d passed, %d failed\n", name, test_passed_, test_failed_); \
    return test_failed_ ? 1 : 0;                                           \
} while (0)

#endif
