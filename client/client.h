/*
 * client.h -- libdustclient: talk to `dustdemd serve` (protocol:
 * proto/PROTOCOL.md).
 *
 * Requests go out on a ZeroMQ REQ socket with the Lazy Pirate pattern
 * (zguide ch. 4): each try waits at most timeout_ms for the reply; on a
 * timeout the socket is closed (LINGER 0: nothing is left to block the
 * exit) and reopened, and the request is sent again, at most `retries`
 * more times.  Every request of the protocol is safe to repeat (submit
 * carries a job id chosen here), so a retry can never create a second job.
 * A daemon that never answers gives DUSTCLIENT_EUNREACHABLE after
 * (retries + 1) * timeout_ms, never a hang.
 *
 * CURVE: with server_key (the daemon's public key file) and client_key
 * (this client's secret key file, `dustdem keygen`), the socket encrypts
 * and authenticates; a daemon that does not list the key simply never
 * answers (EUNREACHABLE).
 *
 * Like proto/, the library never prints and never exits; functions return
 * a dustclient_status and fill err.  Objects: dustclient_new /
 * dustclient_destroy(&c).
 */
#ifndef CLIENT_CLIENT_H
#define CLIENT_CLIENT_H

#include <stdbool.h>
#include <stddef.h>

#include "messages.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DUSTCLIENT_DEFAULT_ENDPOINT "tcp://127.0.0.1:5601"
#define DUSTCLIENT_DEFAULT_TIMEOUT_MS 3000
#define DUSTCLIENT_DEFAULT_RETRIES 2

typedef enum dustclient_status {
    DUSTCLIENT_OK = 0,
    DUSTCLIENT_EINVAL,       /* a bad argument or request (err names it); nothing was sent */
    DUSTCLIENT_ENOMEM,
    DUSTCLIENT_EUNREACHABLE, /* no reply after every try */
    DUSTCLIENT_EPROTO,       /* the reply is not a valid reply to the request */
    DUSTCLIENT_ESERVER,      /* the daemon answered with an error reply (reply->code, reply->message) */
    DUSTCLIENT_ESYS          /* ZeroMQ or a key file failed */
} dustclient_status;

const char *dustclient_strerror(dustclient_status st);

typedef struct dustclient_options {
    const char *endpoint;   /* NULL: DUSTCLIENT_DEFAULT_ENDPOINT */
    int timeout_ms;         /* per try; <= 0: DUSTCLIENT_DEFAULT_TIMEOUT_MS */
    int retries;            /* tries after the first; < 0: DUSTCLIENT_DEFAULT_RETRIES */
    const char *server_key; /* CURVE: the daemon's public key file; NULL: no CURVE */
    const char *client_key; /* CURVE: this client's secret key file */
} dustclient_options;

/* Options with every default (endpoint NULL, timeout 0, retries -1). */
dustclient_options dustclient_options_default(void);

typedef struct dustclient dustclient;

/* Prepares a client (reads the key files; connects lazily). */
dustclient_status dustclient_new(dustclient **out, const dustclient_options *o, char *err, size_t errlen);
void dustclient_destroy(dustclient **c);

const char *dustclient_endpoint(const dustclient *c);

/* Sends req (a fresh request id is set in req->req) and decodes the reply
 * into *reply (always initialised; proto_msg_free it).  An error reply
 * returns DUSTCLIENT_ESERVER with reply->op == PROTO_OP_ERROR. */
dustclient_status dustclient_call(dustclient *c, proto_msg *req, proto_msg *reply, char *err, size_t errlen);

/* The same for arbitrary bytes as one frame (tests and tools): *reply is
 * the reply frame, malloc'd and NUL-terminated (free it). */
dustclient_status dustclient_call_raw(dustclient *c, const void *buf, size_t len, char **reply, size_t *reply_len,
                                      char *err, size_t errlen);

/* Submits a scene (its JSON text; checked here with proto_scene_parse
 * first, so a bad file fails before anything is sent).  job_id NULL or ""
 * picks a random id, so that retries stay idempotent; name may be NULL. */
dustclient_status dustclient_submit(dustclient *c, const char *scene_json, size_t len, const char *job_id,
                                    const char *name, int priority, proto_msg *reply, char *err, size_t errlen);

/* status of one job (job) or of all (job NULL). */
dustclient_status dustclient_status_of(dustclient *c, const char *job, proto_msg *reply, char *err, size_t errlen);
dustclient_status dustclient_result(dustclient *c, const char *job, proto_msg *reply, char *err, size_t errlen);
/* The result and the job's diagnostics.csv (reply->diagnostics_csv; NULL
 * when the job wrote none, e.g. diagnostics off). */
dustclient_status dustclient_result_diagnostics(dustclient *c, const char *job, proto_msg *reply, char *err,
                                                size_t errlen);
dustclient_status dustclient_cancel(dustclient *c, const char *job, proto_msg *reply, char *err, size_t errlen);
dustclient_status dustclient_ping(dustclient *c, proto_msg *reply, char *err, size_t errlen);

/* Submits a campaign document (its JSON text; checked here with
 * proto_campaign_parse first -- every point -- so a bad file fails before
 * anything is sent).  The campaign's id is its name, so a retry or a
 * repeated submit is answered with the same campaign. */
dustclient_status dustclient_campaign_submit(dustclient *c, const char *json, size_t len, int priority,
                                             proto_msg *reply, char *err, size_t errlen);

/* campaign_status, campaign_cancel of one campaign; campaign_list of all. */
dustclient_status dustclient_campaign_status(dustclient *c, const char *id, proto_msg *reply, char *err,
                                             size_t errlen);
dustclient_status dustclient_campaign_cancel(dustclient *c, const char *id, proto_msg *reply, char *err,
                                             size_t errlen);
dustclient_status dustclient_campaign_list(dustclient *c, proto_msg *reply, char *err, size_t errlen);

/* A random job id: 12 characters of [a-z0-9]. */
void dustclient_new_job_id(char *buf, size_t cap);

/* Writes a new CURVE key pair: base.key (secret, mode 0600) and base.pub. */
dustclient_status dustclient_keygen(const char *base, char *public_key, size_t cap, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif /* CLIENT_CLIENT_H */
