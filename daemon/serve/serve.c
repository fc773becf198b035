/*
 * serve.c -- `dustdemd serve`: start-up, the event loop, receiving a
 * request and dispatching it to its handler, and replies (overview:
 * serve.h; protocol: proto/PROTOCOL.md).  The other concerns have files of
 * their own, sharing the server's struct through serve_internal.h: the
 * options (config.c), the job helpers and handlers (on_jobs.c), the
 * campaigns (on_campaigns.c), the mailbox's events (on_events.c), signals,
 * retention and the tick (cron.c).
 *
 *
 * serve_main reads as the design:
 *   prolog  options (table `opts`: command line over config file over
 *           defaults); signals blocked in every thread and read through a
 *           signalfd; the state directory locked (before any bind: a second
 *           daemon on an ipc:// path would steal the first one's socket);
 *           a non-loopback endpoint refused without CURVE; jobs recovered
 *           (jobs.h); the ZAP handler, the ROUTER socket (ZMQ_MAXMSGSIZE,
 *           ZMQ_SNDHWM with ZMQ_ROUTER_MANDATORY),
 *           the mailbox, the store and the workers; READY=1 to systemd.
 *   loop    zmq_poll on the socket, the signalfd and the mailbox's eventfd,
 *           with a 250 ms tick (cron: periodic status files, the stop
 *           deadline, the retention purge once a second).  Requests are answered at once from the loop's own
 *           state, except those that must reach the disk first (submit,
 *           cancel) or read it (result): they wait as "waiters" on a store
 *           task and are answered when its EV_STORE event arrives.
 *   stop    SIGTERM/SIGINT: no new jobs; every running job checkpoints and
 *           stops at its next chunk; requests are still served; once the
 *           workers and the store are idle the daemon exits 0, or 1 at the
 *           --stop-timeout deadline (jobs then resume from their previous
 *           checkpoint).  A second signal exits at once.
 *
 * Every request message gets exactly one reply: a request of several body
 * frames, an empty one, or one that fails to decode gets an error reply
 * (proto_decode names the field), and a reply that cannot be encoded is
 * replaced by an internal error.  Only a peer that exceeds ZMQ_MAXMSGSIZE
 * gets no reply: libzmq disconnects it before the daemon sees anything; and
 * a peer that leaves SERVE_SNDHWM replies unread loses the replies beyond
 * them (dropped, never queued without bound nor waited for).
 */
#define _GNU_SOURCE

#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <zmq.h>

#include "serve.h"
#include "serve_internal.h"

#include "files.h"
#include "hold.h"
#include "log.h"
#include "progress.h"
#include "exit_status.h"

#define SERVE_TICK_MS 250
#define SERVE_MAX_SOCKET_MSG (4 << 20) /* ZMQ_MAXMSGSIZE: larger peers are disconnected */
#define SERVE_BATCH 64                 /* requests handled per poll before looking at events */
/* Replies queued per peer; beyond them a peer's replies are dropped.  Not
 * lower: libzmq 4.3's count of a peer's unread messages lags (it learns of
 * reads in batches of half the mark), and at 8 or 16 a REQ client that reads
 * every reply at once still saw one dropped in some 20,000 exchanges. */
#define SERVE_SNDHWM 64
#define FRAMES_KEPT 12

/* ------------------------------------------------------------- replies */

/* sd_notify(3) without libsystemd: one datagram to $NOTIFY_SOCKET (a no-op
 * when it is unset, as in tests and under Slurm). */
void serve_notify_systemd(const char *state)
{
    const char *path = getenv("NOTIFY_SOCKET");
    if (path == NULL || (path[0] != '/' && path[0] != '@') || strlen(path) >= sizeof(((struct sockaddr_un *)0)->sun_path))
        return;
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return;
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    size_t n = strlen(path);
    memcpy(sa.sun_path, path, n);
    if (sa.sun_path[0] == '@')
        sa.sun_path[0] = '\0';
    sendto(fd, state, strlen(state), MSG_NOSIGNAL, (struct sockaddr *)&sa,
           (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n));
    close(fd);
}

void serve_send_reply(server *s, const route *r, proto_msg *reply)
{
    memcpy(reply->req, r->req, sizeof reply->req);
    char err[512];
    size_t len = 0;
    char *text = proto_encode(reply, &len, err, sizeof err);
    if (text == NULL) {
        log_msg(LOG_LEVEL_ERROR, "cannot encode a %s reply: %s", proto_op_name(reply->op), err);
        proto_msg_error(reply, PROTO_E_INTERNAL, "the daemon could not encode its reply: %s", err);
        text = proto_encode(reply, &len, err, sizeof err);
    }
    static const char last_resort[] =
        "{\"v\":1,\"op\":\"error\",\"ok\":false,\"error\":{\"code\":\"internal\",\"message\":\"out of memory\"}}";
    const char *body = text != NULL ? text : last_resort;
    if (text == NULL)
        len = sizeof last_resort - 1;
    bool sent = true;
    for (int i = 0; i < r->n && sent; i++)
        sent = zmq_send(s->router, r->data[i], r->len[i], ZMQ_SNDMORE | ZMQ_DONTWAIT) >= 0;
    if (sent)
        sent = zmq_send(s->router, body, len, ZMQ_DONTWAIT) >= 0;
    if (!sent) {
        int e = zmq_errno();
        if (e == EAGAIN) {
            /* the peer has SERVE_SNDHWM replies unread: said at 1, 10, 100, ... drops */
            uint64_t n = ++s->dropped_replies;
            uint64_t p = 1;
            while (p <= n / 10)
                p *= 10;
            log_msg(n == p ? LOG_LEVEL_WARNING : LOG_LEVEL_DEBUG,
                    "a %s reply was dropped: its client has %d replies unread (%" PRIu64 " dropped so far)",
                    proto_op_name(reply->op), SERVE_SNDHWM, n);
        } else {
            log_msg(LOG_LEVEL_DEBUG, "a %s reply was dropped: %s", proto_op_name(reply->op), zmq_strerror(e));
        }
    }
    free(text);
}

void serve_reply_error(server *s, const route *r, proto_error_code code, const char *fmt, ...)
{
    char msg[PROTO_TEXT_MAX + 1];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_ERROR, true);
    proto_msg_error(&m, code, "%s", msg);
    serve_send_reply(s, r, &m);
    proto_msg_free(&m);
}

waiter *serve_waiter_new(const route *r, proto_op op, bool existing)
{
    waiter *w = calloc(1, sizeof *w);
    if (w != NULL) {
        w->r = *r;
        w->op = op;
        w->existing = existing;
    }
    return w;
}

void serve_waiters_free(waiter *w)
{
    while (w != NULL) {
        waiter *next = w->next;
        free(w);
        w = next;
    }
}

/* ----------------------------------------------------- receiving */

/* Reads one message (all its frames) from the router and answers it. */
static bool handle_one(server *s)
{
    zmq_msg_t frames[FRAMES_KEPT];
    int kept = 0, total = 0;
    bool more = true;
    while (more) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, s->router, ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&m);
            if (total == 0)
                return false; /* nothing waiting */
            break;            /* cannot happen: the frames of a message arrive together */
        }
        more = zmq_msg_more(&m) != 0;
        total++;
        if (kept < FRAMES_KEPT)
            frames[kept++] = m;
        else
            zmq_msg_close(&m);
    }

    /* The envelope: the identity, and up to the first empty frame if any. */
    route r;
    memset(&r, 0, sizeof r);
    int body_at = 1;
    for (int i = 1; i < kept; i++)
        if (zmq_msg_size(&frames[i]) == 0) {
            body_at = i + 1;
            break;
        }
    if (body_at > ROUTE_MAX)
        body_at = 1;
    for (int i = 0; i < body_at; i++)
        if (zmq_msg_size(&frames[i]) > ROUTE_FRAME_MAX)
            body_at = 1;
    for (int i = 0; i < body_at && i < kept; i++) {
        r.len[i] = zmq_msg_size(&frames[i]);
        memcpy(r.data[i], zmq_msg_data(&frames[i]), r.len[i]);
        r.n++;
    }
    int bodies = total - body_at;
    s->requests++;

    if (bodies != 1) {
        s->bad_requests++;
        if (bodies == 0)
            serve_reply_error(s, &r, PROTO_E_BAD_REQUEST,
                              "empty request: a request is one frame holding a JSON object");
        else
            serve_reply_error(s, &r, PROTO_E_BAD_REQUEST, "a request is one frame, got %d frames after the envelope",
                              bodies);
    } else {
        const zmq_msg_t *body = &frames[body_at];
        proto_msg req;
        char err[PROTO_TEXT_MAX];
        proto_status ps = proto_decode(zmq_msg_data((zmq_msg_t *)body), zmq_msg_size((zmq_msg_t *)body), false,
                                       &req, err, sizeof err);
        memcpy(r.req, req.req, sizeof r.req);
        if (ps != PROTO_OK) {
            s->bad_requests++;
            log_msg(LOG_LEVEL_DEBUG, "bad request (%zu bytes): %s", zmq_msg_size((zmq_msg_t *)body), err);
            serve_reply_error(s, &r, proto_status_code(ps), "%s", err);
        } else {
            switch (req.op) {
            case PROTO_OP_PING:
                on_ping(s, &r);
                break;
            case PROTO_OP_SUBMIT:
                on_submit(s, &r, &req);
                break;
            case PROTO_OP_STATUS:
                on_status(s, &r, &req);
                break;
            case PROTO_OP_RESULT:
                on_result(s, &r, &req);
                break;
            case PROTO_OP_CANCEL:
                on_cancel(s, &r, &req);
                break;
            case PROTO_OP_LIST:
                on_list(s, &r, &req);
                break;
            case PROTO_OP_CAMPAIGN_SUBMIT:
                on_campaign_submit(s, &r, &req);
                break;
            case PROTO_OP_CAMPAIGN_STATUS:
                on_campaign_status(s, &r, &req);
                break;
            case PROTO_OP_CAMPAIGN_LIST:
                on_campaign_list(s, &r);
                break;
            case PROTO_OP_CAMPAIGN_CANCEL:
                on_campaign_cancel(s, &r, &req);
                break;
            case PROTO_OP_ERROR:
            case PROTO_OP_COUNT:
                serve_reply_error(s, &r, PROTO_E_UNKNOWN_OP, "not a request");
                break;
            }
        }
        proto_msg_free(&req);
    }
    for (int i = 0; i < kept; i++)
        zmq_msg_close(&frames[i]);
    return true;
}

/* --------------------------------------------------------- start-up */

static int setup_signals(server *s)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    sigaddset(&set, SIGUSR1);
    /* Blocked here, before any thread exists, so every thread inherits it
     * and the signals only ever arrive through the signalfd. */
    if (pthread_sigmask(SIG_BLOCK, &set, NULL) != 0)
        return -1;
    signal(SIGPIPE, SIG_IGN);
    s->sigfd = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
    return s->sigfd < 0 ? -1 : 0;
}

static int open_socket(server *s, char *err, size_t errlen)
{
    s->router = zmq_socket(s->ctx, ZMQ_ROUTER);
    if (s->router == NULL) {
        snprintf(err, errlen, "cannot create the socket: %s", zmq_strerror(zmq_errno()));
        return -1;
    }
    int linger = 1000, hwm = SERVE_SNDHWM, mandatory = 1;
    int64_t maxmsg = SERVE_MAX_SOCKET_MSG;
    zmq_setsockopt(s->router, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s->router, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    /* A peer that does not read its replies holds at most SERVE_SNDHWM of them here; with
     * ROUTER_MANDATORY a send to a full (or gone) peer fails at once (the sends are ZMQ_DONTWAIT)
     * and the reply is dropped, so such a peer neither grows the daemon nor stalls it. */
    if (zmq_setsockopt(s->router, ZMQ_SNDHWM, &hwm, sizeof hwm) != 0 ||
        zmq_setsockopt(s->router, ZMQ_ROUTER_MANDATORY, &mandatory, sizeof mandatory) != 0) {
        snprintf(err, errlen, "cannot set the socket's send limits: %s", zmq_strerror(zmq_errno()));
        return -1;
    }
    if (s->cfg.curve_secret[0] != '\0') {
        char secret[CURVE_KEY_LEN + 1];
        if (curve_read_key(s->cfg.curve_secret, secret, err, errlen) != 0)
            return -1;
        int rc = curve_server_setup(s->router, secret, err, errlen);
        memset(secret, 0, sizeof secret);
        if (rc != 0)
            return -1;
    }
    if (zmq_bind(s->router, s->cfg.bind) != 0) {
        snprintf(err, errlen, "cannot bind %.900s: %s", s->cfg.bind, zmq_strerror(zmq_errno()));
        return -1;
    }
    char ep[1024];
    size_t eplen = sizeof ep;
    if (zmq_getsockopt(s->router, ZMQ_LAST_ENDPOINT, ep, &eplen) != 0)
        snprintf(ep, sizeof ep, "%s", s->cfg.bind);
    char line[1100];
    int n = snprintf(line, sizeof line, "%s\n", ep);
    char werr[512];
    if (files_write_atomic(s->cfg.state, "endpoint", line, (size_t)n, werr, sizeof werr) != 0)
        log_msg(LOG_LEVEL_WARNING, "cannot record the endpoint: %s", werr);
    log_msg(LOG_LEVEL_NOTICE, "listening on %s%s", ep, s->cfg.curve_secret[0] ? " (CURVE)" : "");
    return 0;
}

static void log_recovery(server *s, size_t loaded)
{
    log_msg(LOG_LEVEL_NOTICE, "state %s: %zu job(s): %zu queued, %zu done, %zu failed, %zu cancelled", s->cfg.state,
            loaded, jobs_count(&s->jobs, PROTO_STATE_QUEUED), jobs_count(&s->jobs, PROTO_STATE_DONE),
            jobs_count(&s->jobs, PROTO_STATE_FAILED), jobs_count(&s->jobs, PROTO_STATE_CANCELLED));
}

static void teardown(server *s, bool join_workers)
{
    if (s->router != NULL)
        zmq_close(s->router);
    curve_zap_stop(&s->zap);
    if (join_workers) {
        executor_destroy(&s->wk);
        store_destroy(&s->st);
        if (s->ev != NULL) {
            event *list = events_pop_all(s->ev);
            while (list != NULL) {
                event *next = list->next;
                if (list->kind == EV_STORE) {
                    serve_waiters_free(list->task->waiters);
                    store_task_free(list->task);
                }
                events_free(list);
                list = next;
            }
            events_destroy(&s->ev);
        }
        if (s->ctx != NULL)
            zmq_ctx_term(s->ctx);
        campaigns_free(&s->camps);
        jobs_free(&s->jobs);
        free(s->slot_job);
    }
    if (s->sigfd >= 0)
        close(s->sigfd);
    if (s->lock_fd >= 0)
        close(s->lock_fd);
}

/* A done job still holding checkpoints its policy drops (a crash between its
 * result and their removal) loses them now (final.h). */
static void apply_keep_finished(server *s)
{
    final_policy p = FINAL_SNAPSHOT;
    final_policy_parse(s->cfg.keep_finished, &p);
    for (size_t i = 0; i < s->jobs.n; i++) {
        job *j = s->jobs.v[i];
        char err[512];
        int removed = 0;
        if (j->st.state == PROTO_STATE_DONE && final_prune(j->dir, p, &removed, err, sizeof err) != 0)
            log_msg(LOG_LEVEL_WARNING, "job=%s: %s", j->st.job, err);
        else if (removed > 0)
            log_msg(LOG_LEVEL_INFO, "job=%s: %d checkpoint(s) of the finished job removed (keep-finished %s)",
                    j->st.job, removed, final_policy_name(p));
    }
}

int serve_main(int argc, char **argv)
{
    /* ---- prolog */
    server sv;
    memset(&sv, 0, sizeof sv);
    server *s = &sv;
    s->sigfd = s->lock_fd = -1;
    int rc = serve_parse_args(argc, argv, &s->cfg);
    if (rc < 0)
        return DUSTDEMD_EXIT_OK;
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    log_level level = LOG_LEVEL_INFO;
    log_level_parse(s->cfg.log_level, &level);
    log_init("dustdemd", level);
    s->t_start = progress_now();

    char err[1024];
    if (serve_parse_engines(&s->cfg, err, sizeof err) != 0 || store_hold_check(err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (hold_check(err, sizeof err) != 0) { /* parsed here, before the worker threads read it */
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (!curve_endpoint_is_local(s->cfg.bind) && s->cfg.curve_secret[0] == '\0') {
        log_msg(LOG_LEVEL_ERROR, "refusing to listen on %s without CURVE: give --curve-secret FILE and "
                                 "--curve-clients DIR (see the README), or bind to 127.0.0.1 or ipc://",
                s->cfg.bind);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (setup_signals(s) != 0) {
        log_msg(LOG_LEVEL_ERROR, "cannot set up signal handling: %s", strerror(errno));
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (files_mkdir_p(s->cfg.state, err, sizeof err) != 0 || files_lock_dir(s->cfg.state, &s->lock_fd, err,
                                                                             sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    char abs_state[PATH_MAX];
    if (realpath(s->cfg.state, abs_state) != NULL && strlen(abs_state) < sizeof s->cfg.state)
        snprintf(s->cfg.state, sizeof s->cfg.state, "%s", abs_state); /* job folders by absolute path (Slurm) */
    if (jobs_init(&s->jobs, s->cfg.state, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    size_t loaded = jobs_load(&s->jobs);
    log_recovery(s, loaded);
    apply_keep_finished(s);
    if (campaigns_init(&s->camps, s->cfg.state, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    size_t camps = campaigns_load(&s->camps, &s->jobs);
    if (camps > 0)
        log_msg(LOG_LEVEL_NOTICE, "state %s: %zu campaign(s)", s->cfg.state, camps);

    s->ctx = zmq_ctx_new();
    /* the executor before the socket: a daemon that cannot reach Slurm never listens */
    if ((s->ev = events_new(err, sizeof err)) == NULL ||
        (s->wk = executor_new(&s->cfg.exec, s->cfg.workers, s->cfg.state, s->ev, err, sizeof err)) == NULL) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    for (size_t i = 0; i < s->jobs.n; i++)
        if (s->jobs.v[i]->st.state == PROTO_STATE_CANCELLED)
            executor_forget(s->wk, s->jobs.v[i]->st.job, s->jobs.v[i]->dir); /* cancelled while nobody watched */
    s->slot_job = calloc((size_t)executor_count(s->wk), sizeof *s->slot_job);
    if (s->ctx == NULL || s->slot_job == NULL) {
        log_msg(LOG_LEVEL_ERROR, "cannot create the ZeroMQ context");
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (s->cfg.curve_secret[0] != '\0' && (s->zap = curve_zap_start(s->ctx, s->cfg.curve_clients, err, sizeof err)) ==
                                              NULL) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (open_socket(s, err, sizeof err) != 0 || (s->st = store_new(s->ev, s->cfg.state, err, sizeof err)) == NULL) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    char where[1024];
    executor_describe(s->wk, where, sizeof where);
    log_msg(LOG_LEVEL_NOTICE, "dustdemd %s serving: %s, threads per job %s, max-queued %d, "
                              "max-particles %d, checkpoint every %g s, engines %s",
            DUST_VERSION, where, s->cfg.threads_per_job > 0 ? "fixed" : "auto", s->cfg.max_queued,
            s->cfg.max_particles, s->cfg.checkpoint_every, s->cfg.engines);
    serve_recover_campaigns(s);
    serve_purge_finished(s); /* what the retention drops of the jobs recovered */
    serve_schedule(s);
    serve_notify_systemd("READY=1\nSTATUS=serving");

    /* ---- loop */
    s->next_status = progress_now() + s->cfg.status_every;
    s->next_purge = progress_now() + 1.0;
    bool creating = false; /* a campaign's jobs are still being created: do not sleep in the poll */
    while (!s->done) {
        zmq_pollitem_t items[3] = {
            {s->router, 0, ZMQ_POLLIN, 0},
            {NULL, s->sigfd, ZMQ_POLLIN, 0},
            {NULL, events_fd(s->ev), ZMQ_POLLIN, 0},
        };
        int p = zmq_poll(items, 3, creating ? 0 : SERVE_TICK_MS);
        if (p < 0 && zmq_errno() != EINTR) {
            log_msg(LOG_LEVEL_ERROR, "zmq_poll: %s", zmq_strerror(zmq_errno()));
            s->exit_code = DUSTDEMD_EXIT_SYSTEM;
            break;
        }
        if (items[1].revents & ZMQ_POLLIN)
            on_signal(s);
        if (items[2].revents & ZMQ_POLLIN)
            on_events(s);
        if (items[0].revents & ZMQ_POLLIN)
            for (int k = 0; k < SERVE_BATCH && handle_one(s); k++)
                ;
        creating = serve_more_jobs(s);
        serve_cron(s);
    }

    /* ---- epilog */
    bool clean = serve_running_count(s) == 0 && s->store_inflight == 0;
    rc = s->exit_code;
    teardown(s, clean);
    return rc;
}
