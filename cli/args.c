/* args.c: messages and the small command-line walker shared by the
 * subcommands; see cli.h. */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

int cli_error(int code, const char *where, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "desliver: %s: ", where);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return code;
}

int cli_fail(const char *where, const dl_err *err)
{
    return cli_error(CLI_FAIL, where, "%s",
                     err->code != DL_OK ? err->msg : "failed");
}

int cli_help(const char *usage)
{
    printf("usage: %s\n", usage);
    return CLI_HELP;
}

int cli_usage(const char *cmd, const char *usage, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "desliver: %s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nusage: %s\n", usage);
    return CLI_USAGE;
}

void cli_args_init(cli_args *a, int argc, char **argv, const char *usage)
{
    memset(a, 0, sizeof *a);
    a->argc = argc;
    a->argv = argv;
    a->i = 1;
    a->cmd = argv[0];
    a->usage = usage;
}

int cli_args_next(cli_args *a, const char **opt, const char **pos)
{
    static char name[64];   /* the CLI is single-threaded */
    *opt = *pos = NULL;
    if (a->i >= a->argc)
        return 0;
    const char *s = a->argv[a->i++];
    if (a->only_positional || s[0] != '-' || s[1] == '\0') {
        *pos = s;
        return 1;
    }
    if (strcmp(s, "--") == 0) {
        a->only_positional = 1;
        return cli_args_next(a, opt, pos);
    }
    const char *eq = strchr(s, '=');
    a->inline_value = NULL;
    if (eq != NULL && s[1] == '-') {
        snprintf(name, sizeof name, "%.*s", (int)(eq - s), s);
        a->inline_value = eq + 1;
        a->name = name;
    } else {
        a->name = s;
    }
    *opt = a->name;
    return 1;
}

int cli_args_value(cli_args *a, const char **value)
{
    if (a->inline_value != NULL) {
        *value = a->inline_value;
        a->inline_value = NULL;
        return CLI_OK;
    }
    if (a->i >= a->argc)
        return cli_usage(a->cmd, a->usage, "%s needs a value", a->name);
    *value = a->argv[a->i++];
    return CLI_OK;
}

int cli_args_flag(cli_args *a)
{
    if (a->inline_value != NULL)
        return cli_usage(a->cmd, a->usage, "%s takes no value", a->name);
    return CLI_OK;
}

int cli_parse_double(cli_args *a, double *v)
{
    const char *s = "";
    int rc = cli_args_value(a, &s);
    if (rc != CLI_OK)
        return rc;
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(*v))
        return cli_usage(a->cmd, a->usage, "%s %s: expected a finite number",
                         a->name, s);
    return CLI_OK;
}

int cli_parse_u64(cli_args *a, uint64_t *v)
{
    const char *s = "";
    int rc = cli_args_value(a, &s);
    if (rc != CLI_OK)
        return rc;
    char *end;
    errno = 0;
    unsigned long long x = strtoull(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || s[0] == '-'
        || s[0] == '+' || s[0] == ' ')
        return cli_usage(a->cmd, a->usage, "%s %s: expected an integer in "
                         "[0, 2^64)", a->name, s);
    *v = (uint64_t)x;
    return CLI_OK;
}

int cli_parse_int(cli_args *a, long long lo, long long hi, long long *v)
{
    const char *s = "";
    int rc = cli_args_value(a, &s);
    if (rc != CLI_OK)
        return rc;
    char *end;
    errno = 0;
    *v = strtoll(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || *v < lo || *v > hi)
        return cli_usage(a->cmd, a->usage, "%s %s: expected an integer in "
                         "[%lld, %lld]", a->name, s, lo, hi);
    return CLI_OK;
}
