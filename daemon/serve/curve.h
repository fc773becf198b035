/*
 * curve.h -- CURVE security for `dustdemd serve`: key files and the ZAP
 * handler that admits only listed client keys.
 *
 * Without a ZAP handler libzmq's CURVE server admits every client that
 * knows the server's public key (encryption without authentication).  So a
 * daemon that listens beyond loopback runs a ZAP handler: a REP socket
 * bound to inproc://zeromq.zap.01 in the daemon's ZeroMQ context, in its
 * own thread, answering each handshake (RFC 27) with 200 when the client's
 * public key is one of the *.pub files of the allowed-keys directory and
 * 400 otherwise.  The directory is read at each handshake, so adding or
 * removing a file takes effect for the next connection without a restart.
 * Plain (NULL-mechanism) clients never get past a CURVE server socket.
 *
 * Key files (written by `dustdem keygen NAME`): NAME.key holds the secret
 * key, NAME.pub the public key, each 40 Z85 characters and a newline.  The
 * public key of a secret key is derived (zmq_curve_public), so a .key file
 * is all a server or client needs of its own.
 */
#ifndef DAEMON_CURVE_H
#define DAEMON_CURVE_H

#include <stdbool.h>
#include <stddef.h>

#define CURVE_KEY_LEN 40

/* Reads a key file (40 Z85 characters, surrounding whitespace allowed). */
int curve_read_key(const char *path, char key[CURVE_KEY_LEN + 1], char *err, size_t errlen);

typedef struct curve_zap curve_zap;

/* Starts the handler thread in ctx; returns once it is bound (so the
 * server socket may bind after it).  NULL with err on failure. */
curve_zap *curve_zap_start(void *ctx, const char *allowed_dir, char *err, size_t errlen);

/* Stops and joins the handler (before the context is terminated). */
void curve_zap_stop(curve_zap **z);

/* Makes sock a CURVE server with this secret key, in the ZAP domain the
 * handler serves; call before zmq_bind. */
int curve_server_setup(void *sock, const char secret[CURVE_KEY_LEN + 1], char *err, size_t errlen);

/* Whether an endpoint stays on this machine: ipc://, inproc://, or tcp://
 * on 127.0.0.0/8, [::1] or localhost. */
bool curve_endpoint_is_local(const char *endpoint);

#endif /* DAEMON_CURVE_H */
