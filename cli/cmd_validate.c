/* cmd_validate.c: `desliver validate IN`: parses the input and checks its
 * geometry (dl_validate_points) and options, without triangulating; prints
 * "ok" (exit 0) or the error (exit 1). The HTTP service runs it on a job's
 * input before queueing it. */
#include "cli.h"

#include <string.h>

static const char USAGE[] = "desliver validate IN";

int cli_validate(int argc, char **argv)
{
    cli_args a;
    const char *opt, *pos, *in = NULL;
    cli_args_init(&a, argc, argv, USAGE);
    while (cli_args_next(&a, &opt, &pos)) {
        if (pos != NULL && in == NULL)
            in = pos;
        else if (pos != NULL)
            return cli_usage(a.cmd, USAGE, "unexpected argument '%s'", pos);
        else if (strcmp(opt, "-h") == 0 || strcmp(opt, "--help") == 0) {
            cli_help(USAGE);
            return CLI_OK;
        } else {
            return cli_usage(a.cmd, USAGE, "unknown option '%s'", opt);
        }
    }
    if (in == NULL)
        return cli_usage(argv[0], USAGE, "needs an input file ('-': stdin)");
    dlj_doc doc;
    dl_err err = {0, ""};
    int rc = cli_read_input(in, &doc, &err);
    if (rc == DL_OK)
        rc = dlj_doc_validate(&doc, &err);
    dlj_doc_free(&doc);
    if (rc != DL_OK)
        return cli_fail(in, &err);
    puts("ok");
    return CLI_OK;
}
