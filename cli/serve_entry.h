/* serve_entry.h: the entry point of `desliver serve`, defined by the server
 * layer (server/serve.c). argv[0] is "serve", the rest its arguments;
 * returns the process exit code. */
#ifndef DL_CLI_SERVE_ENTRY_H
#define DL_CLI_SERVE_ENTRY_H

int dls_serve_main(int argc, char **argv);

#endif
