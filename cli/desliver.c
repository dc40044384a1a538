/* desliver.c: the command line, `desliver gen|clean|stats|validate|export|
 * serve`.
 * Each subcommand lives in its own file (cmd_*.c) and returns the exit
 * code: 0 ok, 1 bad input or failure, 2 usage. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "serve_entry.h"

static const char USAGE[] =
    "usage: desliver COMMAND [ARGS]\n"
    "  gen {grid|jittered|poisson|uniform|box} N [--jitter A] [--periodic]\n"
    "      [--seed S] [-o FILE]            deterministic test point sets\n"
    "  clean IN [-o OUT] [--max-impact F] [--target-dihedral D]\n"
    "      [--time-limit S] [--seed S] [--threads N] [--peel|--no-peel]\n"
    "      [--snap-box|--no-snap-box] [--pass|--no-pass] [--quiet]\n"
    "      [--progress-fd FD]\n"
    "                                      remove slivers (IN: .json/.node,"
    " '-')\n"
    "                                      OUT: .json, .vtu, .node/.ele\n"
    "  stats FILE [--json]                 quality of a mesh (.json, .vtu,\n"
    "                                      .node/.ele)\n"
    "  validate IN                         check an input, print \"ok\"\n"
    "  export MESH -o OUT [--original PTS] convert a mesh (.json, .vtu,\n"
    "                                      .node/.ele) to OUT's format\n"
    "  serve [OPTIONS]                     the HTTP service (serve --help)\n";

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs(USAGE, stderr);
        return CLI_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0
        || strcmp(cmd, "help") == 0) {
        fputs(USAGE, stdout);
        return CLI_OK;
    }
    if (strcmp(cmd, "serve") == 0)
        return dls_serve_main(argc - 1, argv + 1);
    /* a closed output pipe must give a write error, not kill us */
    signal(SIGPIPE, SIG_IGN);
    if (strcmp(cmd, "gen") == 0)
        return cli_gen(argc - 1, argv + 1);
    if (strcmp(cmd, "clean") == 0)
        return cli_clean(argc - 1, argv + 1);
    if (strcmp(cmd, "stats") == 0)
        return cli_stats(argc - 1, argv + 1);
    if (strcmp(cmd, "validate") == 0)
        return cli_validate(argc - 1, argv + 1);
    if (strcmp(cmd, "export") == 0)
        return cli_export(argc - 1, argv + 1);
    fprintf(stderr, "desliver: unknown command '%s'\n%s", cmd, USAGE);
    return CLI_USAGE;
}
