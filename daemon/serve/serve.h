/*
 * serve.h -- `dustdemd serve`: the job server.
 *
 *   dustdemd serve [--state DIR] [--bind ENDPOINT] [--config FILE] [OPTION VALUE ...]
 *
 * One event-loop thread owns a ROUTER socket, the job table and the
 * campaigns (campaigns.h: a study whose runs are ordinary jobs); worker
 * threads run the simulations (workers.h), a store thread writes the job
 * folders (store.h), and with CURVE a ZAP thread admits clients (curve.h).
 * The protocol is proto/PROTOCOL.md; the options are the table in config.c
 * (`dustdemd serve --help` prints it).
 *
 * Exit status: 0 after a clean stop (SIGTERM/SIGINT: running jobs are
 * checkpointed, in-flight requests answered); 1 system error (the state
 * directory is locked by another daemon, cannot bind, a stop that ran past
 * --stop-timeout); 2 usage error (bad option, a non-loopback endpoint
 * without CURVE).
 */
#ifndef DAEMON_SERVE_H
#define DAEMON_SERVE_H

/* argv[0] is "serve".  Returns the exit status above. */
int serve_main(int argc, char **argv);

#endif /* DAEMON_SERVE_H */
