/*
 * client.c -- libdustclient: Lazy Pirate requests over ZeroMQ (client.h).
 *
 * Layout: status names; key files; the socket (open with options, close
 * with LINGER 0); the Lazy Pirate exchange (lp_exchange: send, poll,
 * reopen, resend); typed calls on top; job ids; keygen.
 *
 * One ZeroMQ context per client object; the socket is used only by the
 * calling thread.  A reply must carry the request id that was sent
 * (protocol field "req"), so even a confused peer cannot hand one
 * request's answer to another.
 */
#define _GNU_SOURCE

#include "client.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <zmq.h>

#include "campaign.h"
#include "scene.h"

#define KEY_LEN 40

struct dustclient {
    void *ctx, *sock;
    char endpoint[1024];
    int timeout_ms, retries;
    bool curve;
    char server_pub[KEY_LEN + 1], client_pub[KEY_LEN + 1], client_sec[KEY_LEN + 1];
};

const char *dustclient_strerror(dustclient_status st)
{
    switch (st) {
    case DUSTCLIENT_OK:
        return "ok";
    case DUSTCLIENT_EINVAL:
        return "invalid request";
    case DUSTCLIENT_ENOMEM:
        return "out of memory";
    case DUSTCLIENT_EUNREACHABLE:
        return "daemon unreachable";
    case DUSTCLIENT_EPROTO:
        return "bad reply";
    case DUSTCLIENT_ESERVER:
        return "refused by the daemon";
    case DUSTCLIENT_ESYS:
        return "system error";
    }
    return "unknown";
}

dustclient_options dustclient_options_default(void)
{
    dustclient_options o;
    memset(&o, 0, sizeof o);
    o.retries = -1;
    return o;
}

/* ------------------------------------------------------------ key files */

static dustclient_status read_key(const char *path, char key[KEY_LEN + 1], char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, errlen, "cannot open key file %s: %s", path, strerror(errno));
        return DUSTCLIENT_ESYS;
    }
    char buf[256];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    char *a = buf;
    while (*a == ' ' || *a == '\t' || *a == '\n' || *a == '\r')
        a++;
    size_t k = strcspn(a, " \t\r\n");
    uint8_t bin[32];
    if (k != KEY_LEN) {
        snprintf(err, errlen, "%s does not hold a CURVE key (40 Z85 characters)", path);
        return DUSTCLIENT_EINVAL;
    }
    memcpy(key, a, KEY_LEN);
    key[KEY_LEN] = '\0';
    if (zmq_z85_decode(bin, key) == NULL) {
        snprintf(err, errlen, "%s does not hold a CURVE key (not Z85)", path);
        return DUSTCLIENT_EINVAL;
    }
    return DUSTCLIENT_OK;
}

/* ------------------------------------------------------------- socket */

static void close_socket(dustclient *c)
{
    if (c->sock != NULL) {
        int zero = 0;
        zmq_setsockopt(c->sock, ZMQ_LINGER, &zero, sizeof zero);
        zmq_close(c->sock);
        c->sock = NULL;
    }
}

static dustclient_status open_socket(dustclient *c, char *err, size_t errlen)
{
    c->sock = zmq_socket(c->ctx, ZMQ_REQ);
    if (c->sock == NULL) {
        snprintf(err, errlen, "cannot create a socket: %s", zmq_strerror(zmq_errno()));
        return DUSTCLIENT_ESYS;
    }
    int zero = 0;
    int64_t maxmsg = (int64_t)PROTO_MAX_REPLY + 4096;
    zmq_setsockopt(c->sock, ZMQ_LINGER, &zero, sizeof zero);
    zmq_setsockopt(c->sock, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    if (c->curve && (zmq_setsockopt(c->sock, ZMQ_CURVE_SERVERKEY, c->server_pub, KEY_LEN) != 0 ||
                     zmq_setsockopt(c->sock, ZMQ_CURVE_PUBLICKEY, c->client_pub, KEY_LEN) != 0 ||
                     zmq_setsockopt(c->sock, ZMQ_CURVE_SECRETKEY, c->client_sec, KEY_LEN) != 0)) {
        snprintf(err, errlen, "cannot set the CURVE keys: %s", zmq_strerror(zmq_errno()));
        close_socket(c);
        return DUSTCLIENT_ESYS;
    }
    if (zmq_connect(c->sock, c->endpoint) != 0) {
        snprintf(err, errlen, "cannot connect to %s: %s", c->endpoint, zmq_strerror(zmq_errno()));
        close_socket(c);
        return DUSTCLIENT_EINVAL;
    }
    return DUSTCLIENT_OK;
}

dustclient_status dustclient_new(dustclient **out, const dustclient_options *o, char *err, size_t errlen)
{
    *out = NULL;
    dustclient *c = calloc(1, sizeof *c);
    if (c == NULL) {
        snprintf(err, errlen, "out of memory");
        return DUSTCLIENT_ENOMEM;
    }
    const char *ep = o->endpoint != NULL && o->endpoint[0] != '\0' ? o->endpoint : DUSTCLIENT_DEFAULT_ENDPOINT;
    if (strlen(ep) >= sizeof c->endpoint) {
        snprintf(err, errlen, "endpoint too long");
        free(c);
        return DUSTCLIENT_EINVAL;
    }
    snprintf(c->endpoint, sizeof c->endpoint, "%s", ep);
    c->timeout_ms = o->timeout_ms > 0 ? o->timeout_ms : DUSTCLIENT_DEFAULT_TIMEOUT_MS;
    c->retries = o->retries >= 0 ? o->retries : DUSTCLIENT_DEFAULT_RETRIES;
    bool have_server = o->server_key != NULL && o->server_key[0] != '\0';
    bool have_client = o->client_key != NULL && o->client_key[0] != '\0';
    if (have_server != have_client) {
        snprintf(err, errlen, "CURVE needs both the server's public key and this client's secret key");
        free(c);
        return DUSTCLIENT_EINVAL;
    }
    if (have_server) {
        dustclient_status st = read_key(o->server_key, c->server_pub, err, errlen);
        if (st == DUSTCLIENT_OK)
            st = read_key(o->client_key, c->client_sec, err, errlen);
        if (st == DUSTCLIENT_OK && zmq_curve_public(c->client_pub, c->client_sec) != 0) {
            snprintf(err, errlen, "cannot derive the public key of %s: %s", o->client_key, zmq_strerror(zmq_errno()));
            st = DUSTCLIENT_ESYS;
        }
        if (st != DUSTCLIENT_OK) {
            memset(c, 0, sizeof *c);
            free(c);
            return st;
        }
        c->curve = true;
    }
    c->ctx = zmq_ctx_new();
    if (c->ctx == NULL) {
        snprintf(err, errlen, "cannot create a ZeroMQ context: %s", zmq_strerror(zmq_errno()));
        free(c);
        return DUSTCLIENT_ESYS;
    }
    *out = c;
    return DUSTCLIENT_OK;
}

void dustclient_destroy(dustclient **cp)
{
    if (cp == NULL || *cp == NULL)
        return;
    dustclient *c = *cp;
    close_socket(c);
    zmq_ctx_term(c->ctx);
    memset(c->client_sec, 0, sizeof c->client_sec);
    free(c);
    *cp = NULL;
}

const char *dustclient_endpoint(const dustclient *c)
{
    return c->endpoint;
}

/* ---------------------------------------------------------- Lazy Pirate */

/* Sends buf and waits for one reply frame, reopening the socket after
 * each timeout; *reply is malloc'd and NUL-terminated. */
static dustclient_status lp_exchange(dustclient *c, const void *buf, size_t len, char **reply, size_t *rlen,
                                     char *err, size_t errlen)
{
    *reply = NULL;
    *rlen = 0;
    for (int attempt = 0; attempt <= c->retries; attempt++) {
        if (c->sock == NULL) {
            dustclient_status st = open_socket(c, err, errlen);
            if (st != DUSTCLIENT_OK)
                return st;
        }
        if (zmq_send(c->sock, buf, len, 0) < 0) {
            int e = zmq_errno();
            close_socket(c);
            if (e == EINTR)
                continue;
            snprintf(err, errlen, "cannot send to %s: %s", c->endpoint, zmq_strerror(e));
            return DUSTCLIENT_ESYS;
        }
        zmq_pollitem_t item = {c->sock, 0, ZMQ_POLLIN, 0};
        int p = zmq_poll(&item, 1, c->timeout_ms);
        if (p > 0 && (item.revents & ZMQ_POLLIN)) {
            zmq_msg_t m;
            zmq_msg_init(&m);
            if (zmq_msg_recv(&m, c->sock, 0) < 0) {
                zmq_msg_close(&m);
                close_socket(c);
                continue;
            }
            bool more = zmq_msg_more(&m) != 0;
            size_t n = zmq_msg_size(&m);
            char *out = malloc(n + 1);
            if (out != NULL) {
                memcpy(out, zmq_msg_data(&m), n);
                out[n] = '\0';
            }
            zmq_msg_close(&m);
            if (more) {
                /* not this protocol: drain and give up on this socket */
                close_socket(c);
                free(out);
                snprintf(err, errlen, "the reply from %s has several frames", c->endpoint);
                return DUSTCLIENT_EPROTO;
            }
            if (out == NULL) {
                snprintf(err, errlen, "out of memory");
                return DUSTCLIENT_ENOMEM;
            }
            *reply = out;
            *rlen = n;
            return DUSTCLIENT_OK;
        }
        /* No reply in time: the socket is confused; close it, open a new one. */
        close_socket(c);
    }
    snprintf(err, errlen,
             "no reply from %s after %d tr%s of %.3g s (is dustdemd serve running there? with CURVE, is this "
             "client's key allowed?)",
             c->endpoint, c->retries + 1, c->retries == 0 ? "y" : "ies", c->timeout_ms / 1000.0);
    return DUSTCLIENT_EUNREACHABLE;
}

dustclient_status dustclient_call_raw(dustclient *c, const void *buf, size_t len, char **reply, size_t *reply_len,
                                      char *err, size_t errlen)
{
    return lp_exchange(c, buf, len, reply, reply_len, err, errlen);
}

static void random_text(char *buf, size_t n)
{
    static const char chars[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    unsigned char rnd[64];
    if (n > sizeof rnd)
        n = sizeof rnd;
    size_t got = 0;
    while (got < n) {
        ssize_t r = getrandom(rnd + got, n - got, 0);
        if (r > 0) {
            got += (size_t)r;
        } else if (errno != EINTR) {
            struct timespec ts;
            clock_gettime(CLOCK_REALTIME, &ts);
            uint64_t v = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 30) ^ ((uint64_t)getpid() << 48);
            for (; got < n; got++, v = v * 6364136223846793005ULL + 1442695040888963407ULL)
                rnd[got] = (unsigned char)(v >> 56);
        }
    }
    for (size_t i = 0; i < n; i++)
        buf[i] = chars[rnd[i] % (sizeof chars - 1)];
    buf[n] = '\0';
}

void dustclient_new_job_id(char *buf, size_t cap)
{
    if (cap == 0)
        return;
    random_text(buf, cap - 1 < 12 ? cap - 1 : 12);
}

dustclient_status dustclient_call(dustclient *c, proto_msg *req, proto_msg *reply, char *err, size_t errlen)
{
    proto_msg_init(reply, req->op, true);
    random_text(req->req, 16);
    size_t len = 0;
    char *text = proto_encode(req, &len, err, errlen);
    if (text == NULL)
        return DUSTCLIENT_EINVAL;
    char *rtext = NULL;
    size_t rlen = 0;
    dustclient_status st = lp_exchange(c, text, len, &rtext, &rlen, err, errlen);
    free(text);
    if (st != DUSTCLIENT_OK)
        return st;
    char msg[PROTO_TEXT_MAX + 64];
    proto_status ps = proto_decode(rtext, rlen, true, reply, msg, sizeof msg);
    free(rtext);
    if (ps != PROTO_OK) {
        snprintf(err, errlen, "bad reply from %s: %s", c->endpoint, msg);
        return ps == PROTO_ENOMEM ? DUSTCLIENT_ENOMEM : DUSTCLIENT_EPROTO;
    }
    if (strcmp(reply->req, req->req) != 0) {
        snprintf(err, errlen, "the reply from %s answers another request", c->endpoint);
        proto_msg_free(reply);
        proto_msg_init(reply, req->op, true);
        return DUSTCLIENT_EPROTO;
    }
    if (reply->op == PROTO_OP_ERROR) {
        snprintf(err, errlen, "%s: %s", proto_error_name(reply->code), reply->message);
        return DUSTCLIENT_ESERVER;
    }
    if (reply->op != req->op) {
        snprintf(err, errlen, "the reply from %s is a %s reply to a %s request", c->endpoint,
                 proto_op_name(reply->op), proto_op_name(req->op));
        return DUSTCLIENT_EPROTO;
    }
    return DUSTCLIENT_OK;
}

/* ------------------------------------------------------------ typed calls */

static dustclient_status job_call(dustclient *c, proto_op op, const char *job, proto_msg *reply, char *err,
                                  size_t errlen)
{
    proto_msg req;
    proto_msg_init(&req, op, false);
    if (job != NULL) {
        if (!proto_job_id_valid(job, err, errlen)) {
            proto_msg_init(reply, op, true);
            return DUSTCLIENT_EINVAL;
        }
        snprintf(req.job, sizeof req.job, "%s", job);
    }
    dustclient_status st = dustclient_call(c, &req, reply, err, errlen);
    proto_msg_free(&req);
    return st;
}

dustclient_status dustclient_submit(dustclient *c, const char *scene_json, size_t len, const char *job_id,
                                    const char *name, int priority, proto_msg *reply, char *err, size_t errlen)
{
    proto_msg req;
    proto_msg_init(&req, PROTO_OP_SUBMIT, false);
    proto_msg_init(reply, PROTO_OP_SUBMIT, true);
    char msg[PROTO_TEXT_MAX];
    if (proto_scene_parse(scene_json, len, &req.scene, msg, sizeof msg) != DUST_OK) {
        snprintf(err, errlen, "%s", msg);
        return DUSTCLIENT_EINVAL;
    }
    req.scene_json = malloc(len + 1);
    if (req.scene_json == NULL) {
        snprintf(err, errlen, "out of memory");
        return DUSTCLIENT_ENOMEM;
    }
    memcpy(req.scene_json, scene_json, len);
    req.scene_json[len] = '\0';
    if (job_id != NULL && job_id[0] != '\0') {
        if (!proto_job_id_valid(job_id, err, errlen)) {
            proto_msg_free(&req);
            return DUSTCLIENT_EINVAL;
        }
        snprintf(req.job, sizeof req.job, "%s", job_id);
    } else {
        dustclient_new_job_id(req.job, sizeof req.job);
    }
    if (name != NULL)
        snprintf(req.name, sizeof req.name, "%s", name);
    req.priority = priority;
    dustclient_status st = dustclient_call(c, &req, reply, err, errlen);
    proto_msg_free(&req);
    return st;
}

dustclient_status dustclient_status_of(dustclient *c, const char *job, proto_msg *reply, char *err, size_t errlen)
{
    return job_call(c, PROTO_OP_STATUS, job, reply, err, errlen);
}

dustclient_status dustclient_result(dustclient *c, const char *job, proto_msg *reply, char *err, size_t errlen)
{
    return job_call(c, PROTO_OP_RESULT, job, reply, err, errlen);
}

dustclient_status dustclient_result_diagnostics(dustclient *c, const char *job, proto_msg *reply, char *err,
                                                size_t errlen)
{
    proto_msg req;
    proto_msg_init(&req, PROTO_OP_RESULT, false);
    if (!proto_job_id_valid(job, err, errlen)) {
        proto_msg_init(reply, PROTO_OP_RESULT, true);
        return DUSTCLIENT_EINVAL;
    }
    snprintf(req.job, sizeof req.job, "%s", job);
    req.diagnostics = true;
    dustclient_status st = dustclient_call(c, &req, reply, err, errlen);
    proto_msg_free(&req);
    return st;
}

dustclient_status dustclient_cancel(dustclient *c, const char *job, proto_msg *reply, char *err, size_t errlen)
{
    return job_call(c, PROTO_OP_CANCEL, job, reply, err, errlen);
}

dustclient_status dustclient_ping(dustclient *c, proto_msg *reply, char *err, size_t errlen)
{
    return job_call(c, PROTO_OP_PING, NULL, reply, err, errlen);
}

dustclient_status dustclient_campaign_submit(dustclient *c, const char *json, size_t len, int priority,
                                             proto_msg *reply, char *err, size_t errlen)
{
    proto_msg req;
    proto_msg_init(&req, PROTO_OP_CAMPAIGN_SUBMIT, false);
    proto_msg_init(reply, PROTO_OP_CAMPAIGN_SUBMIT, true);
    char msg[PROTO_TEXT_MAX];
    dust_status ds = proto_campaign_parse(json, len, &req.definition, msg, sizeof msg);
    if (ds != DUST_OK) {
        snprintf(err, errlen, "%s", msg);
        return ds == DUST_ENOMEM ? DUSTCLIENT_ENOMEM : DUSTCLIENT_EINVAL;
    }
    req.priority = priority;
    dustclient_status st = dustclient_call(c, &req, reply, err, errlen);
    proto_msg_free(&req);
    return st;
}

static dustclient_status campaign_call(dustclient *c, proto_op op, const char *id, proto_msg *reply, char *err,
                                       size_t errlen)
{
    proto_msg req;
    proto_msg_init(&req, op, false);
    if (id != NULL) {
        if (!proto_job_id_valid(id, err, errlen) || strlen(id) > PROTO_CAMPAIGN_NAME_MAX) {
            if (strlen(id) > PROTO_CAMPAIGN_NAME_MAX)
                snprintf(err, errlen, "campaign id '%.60s' is longer than %d characters", id, PROTO_CAMPAIGN_NAME_MAX);
            proto_msg_init(reply, op, true);
            return DUSTCLIENT_EINVAL;
        }
        snprintf(req.campaign, sizeof req.campaign, "%s", id);
    }
    dustclient_status st = dustclient_call(c, &req, reply, err, errlen);
    proto_msg_free(&req);
    return st;
}

dustclient_status dustclient_campaign_status(dustclient *c, const char *id, proto_msg *reply, char *err,
                                             size_t errlen)
{
    return campaign_call(c, PROTO_OP_CAMPAIGN_STATUS, id, reply, err, errlen);
}

dustclient_status dustclient_campaign_cancel(dustclient *c, const char *id, proto_msg *reply, char *err,
                                             size_t errlen)
{
    return campaign_call(c, PROTO_OP_CAMPAIGN_CANCEL, id, reply, err, errlen);
}

dustclient_status dustclient_campaign_list(dustclient *c, proto_msg *reply, char *err, size_t errlen)
{
    return campaign_call(c, PROTO_OP_CAMPAIGN_LIST, NULL, reply, err, errlen);
}

/* ---------------------------------------------------------------- keygen */

static dustclient_status write_key(const char *path, const char *key, mode_t mode, char *err, size_t errlen)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd < 0) {
        snprintf(err, errlen, "cannot create %s: %s", path, strerror(errno));
        return DUSTCLIENT_ESYS;
    }
    char line[KEY_LEN + 2];
    memcpy(line, key, KEY_LEN);
    line[KEY_LEN] = '\n';
    ssize_t w = write(fd, line, KEY_LEN + 1);
    int rc = fsync(fd);
    close(fd);
    if (w != KEY_LEN + 1 || rc != 0) {
        snprintf(err, errlen, "cannot write %s: %s", path, strerror(errno));
        unlink(path);
        return DUSTCLIENT_ESYS;
    }
    return DUSTCLIENT_OK;
}

dustclient_status dustclient_keygen(const char *base, char *public_key, size_t cap, char *err, size_t errlen)
{
    char pub[KEY_LEN + 1], sec[KEY_LEN + 1];
    if (zmq_curve_keypair(pub, sec) != 0) {
        snprintf(err, errlen, "cannot make a key pair: %s", zmq_strerror(zmq_errno()));
        return DUSTCLIENT_ESYS;
    }
    size_t n = strlen(base) + 8;
    char *kpath = malloc(n), *ppath = malloc(n);
    dustclient_status st = DUSTCLIENT_ENOMEM;
    if (kpath != NULL && ppath != NULL) {
        snprintf(kpath, n, "%s.key", base);
        snprintf(ppath, n, "%s.pub", base);
        st = write_key(kpath, sec, 0600, err, errlen);
        if (st == DUSTCLIENT_OK) {
            st = write_key(ppath, pub, 0644, err, errlen);
            if (st != DUSTCLIENT_OK)
                unlink(kpath);
        }
    } else {
        snprintf(err, errlen, "out of memory");
    }
    if (st == DUSTCLIENT_OK && public_key != NULL)
        snprintf(public_key, cap, "%s", pub);
    memset(sec, 0, sizeof sec);
    free(kpath);
    free(ppath);
    return st;
}
