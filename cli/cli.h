/* cli.h: what the subcommands of `desliver` share (internal to cli/).
 * Exit codes: CLI_OK 0, CLI_FAIL 1 (bad input or a failure), CLI_USAGE 2.
 * Every message goes to stderr as "desliver: <where>: <message>". */
#ifndef DL_CLI_H
#define DL_CLI_H

#include <stdint.h>
#include <stdio.h>

#include "clean.h"
#include "err.h"
#include "json_in.h"
#include "mesh.h"

enum { CLI_OK = 0, CLI_FAIL = 1, CLI_USAGE = 2 };
#define CLI_HELP (-1)  /* a parser printed the help: the command exits 0 */

/* Subcommands: argv[0] is the subcommand's name. */
int cli_gen(int argc, char **argv);
int cli_clean(int argc, char **argv);
int cli_stats(int argc, char **argv);
int cli_validate(int argc, char **argv);
int cli_export(int argc, char **argv);

/* Prints "desliver: where: message" and returns code. */
int cli_error(int code, const char *where, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prints err's message for where; returns CLI_FAIL. */
int cli_fail(const char *where, const dl_err *err);

/* Prints "usage: ..." on stdout; returns CLI_HELP. */
int cli_help(const char *usage);

/* Prints "desliver: cmd: message" and the usage line; returns CLI_USAGE. */
int cli_usage(const char *cmd, const char *usage, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* ---- argument parsing (args.c) ---- */

/* A command line walker: options may be "--name value" or "--name=value";
 * "--" ends the options; "-" alone is a positional argument. */
typedef struct cli_args {
    int argc, i;
    char **argv;
    const char *cmd, *usage;
    const char *name;   /* current option, without its "=value" */
    const char *inline_value;
    int only_positional;
} cli_args;

void cli_args_init(cli_args *a, int argc, char **argv, const char *usage);

/* Next argument: returns 1 and sets *opt (option name, e.g. "--seed") or
 * *pos (positional), 0 at the end. */
int cli_args_next(cli_args *a, const char **opt, const char **pos);

/* The value of the current option; CLI_USAGE (message printed) when it is
 * missing. */
int cli_args_value(cli_args *a, const char **value);

/* For flags that take no value: CLI_USAGE when "--flag=value" was given. */
int cli_args_flag(cli_args *a);

/* Value parsers: print a usage error naming the option on failure. */
int cli_parse_double(cli_args *a, double *v);
int cli_parse_u64(cli_args *a, uint64_t *v);
int cli_parse_int(cli_args *a, long long lo, long long hi, long long *v);

/* ---- files (files.c) ---- */

/* 1 when path ends with ext (".json"), case-insensitively. */
int cli_has_ext(const char *path, const char *ext);

/* Reads a point set or mesh for clean/validate: .node files by the node
 * reader, .vtu and .ele (a .node/.ele pair) as meshes (these formats carry
 * no options), everything else ('-' too) as JSON. */
int cli_read_input(const char *path, dlj_doc *doc, dl_err *err);

/* Reads a mesh for stats: .json (or '-'), .vtu, or a .node/.ele pair named
 * by either file. *has_tets is 0 for a JSON point set. On failure *m is
 * empty (dl_mesh_free is a no-op); so is *doc for cli_read_input. */
int cli_read_mesh(const char *path, dl_mesh *m, int *has_tets, dl_err *err);

/* The path of the same name with another extension: "a.node" -> "a.ele".
 * Returns a new string (free()) or NULL. */
char *cli_sibling(const char *path, const char *ext);

/* Output: "-" is stdout; files are written under a temporary name and
 * renamed by cli_out_close when everything went well (no half files). */
typedef struct cli_out {
    FILE *f;
    char *path, *tmp;   /* NULL for stdout */
} cli_out;

int cli_out_open(cli_out *o, const char *path, dl_err *err);
/* Closes; renames into place when ok, else removes the temporary file.
 * Returns DL_OK or the error of the final flush/close/rename. */
int cli_out_close(cli_out *o, int ok, dl_err *err);

/* ---- progress (progress.c) ---- */

typedef struct cli_progress {
    int tty;          /* human progress on stderr */
    int fd;           /* machine progress "progress PHASE FRACTION\n", or -1 */
    double start, last, last_tty; /* clock, last fd and tty writes */
    const char *last_phase;
    int shown;        /* something is on the stderr line */
} cli_progress;

void cli_progress_init(cli_progress *p, int quiet, int fd);
/* A dl_progress_fn; ctx is a cli_progress. */
int cli_progress_cb(void *ctx, const char *phase, double fraction);
/* Clears the stderr line. */
void cli_progress_done(cli_progress *p);

#endif
