/* serve.h: `desliver serve`, the HTTP service (issue 3). The CLI's main
 * hands its arguments over when the subcommand is "serve". */
#ifndef DLS_SERVE_H
#define DLS_SERVE_H

/* Runs the daemon until SIGTERM or SIGINT, then drains (stops accepting,
 * lets running jobs finish for up to --grace seconds) and returns 0; 2 on
 * bad flags, 1 when it cannot start. argv[0] is "serve". Prints
 * "listening on ADDR:PORT" on stdout once it accepts connections.
 * [fails: returns non-zero] */
int dls_serve_main(int argc, char **argv);

#endif
