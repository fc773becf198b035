/*
 * serve_internal.h -- private to the files of `dustdemd serve` (serve.c,
 * config.c, on_jobs.c, on_campaigns.c, on_events.c, cron.c): its options
 * (serve_config, filled by config.c), the envelope of a request kept to
 * reply later (route), a request waiting on a store task (waiter), the
 * server's state (server, owned by the event-loop thread), and the
 * functions those files call in one another (serve_*, and the request
 * handlers on_*).  Nothing outside daemon/serve/
 * includes it; the public entry point is serve.h.
 */
#ifndef DAEMON_SERVE_INTERNAL_H
#define DAEMON_SERVE_INTERNAL_H

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "campaigns.h"
#include "curve.h"
#include "dust.h"
#include "events.h"
#include "executor.h"
#include "jobs.h"
#include "messages.h"
#include "store.h"

#define ROUTE_MAX 8       /* envelope frames kept for a reply */
#define ROUTE_FRAME_MAX 255

/* The options (the table `opts` of config.c). */
typedef struct serve_config {
    char state[STORE_PATH_MAX];
    char bind[1024];
    int workers;
    int threads_per_job;
    int max_queued;
    int max_particles;
    double checkpoint_every;
    int checkpoint_keep;
    double stop_timeout;
    double status_every;
    char curve_secret[STORE_PATH_MAX];
    char curve_clients[STORE_PATH_MAX];
    char log_level[16];
    char keep_finished[16];
    int retain_count;      /* finished jobs kept (retain-finished-count); 0: every one */
    double retain_seconds; /* seconds a finished job is kept (retain-finished-seconds); 0: forever */
    executor_config exec;
    char engines[64];
    unsigned engine_mask; /* bit e: jobs may ask for dust_engine e (from engines) */
} serve_config;

/* The envelope of a request (frames up to its body), kept to reply later. */
typedef struct route {
    int n;
    size_t len[ROUTE_MAX];
    unsigned char data[ROUTE_MAX][ROUTE_FRAME_MAX];
    char req[PROTO_REQ_ID_MAX + 1];
} route;

typedef struct waiter {
    route r;
    proto_op op;
    bool existing; /* submit, campaign_submit: it existed before this request */
    struct waiter *next;
} waiter;

typedef struct server {
    serve_config cfg;
    void *ctx, *router;
    curve_zap *zap;
    events *ev;
    store *st;
    executor *wk;              /* where the jobs run: local workers or Slurm (executor.h) */
    jobs jobs;
    campaigns camps;
    job **slot_job;
    int sigfd, lock_fd;
    bool stopping, done;
    int exit_code;
    double t_start, stop_deadline, next_status, next_extend, next_purge;
    size_t store_inflight;
    uint64_t requests, bad_requests;
    uint64_t dropped_replies; /* to peers with SERVE_SNDHWM replies unread */
} server;

/* config.c: the options */
int serve_parse_engines(serve_config *cfg, char *err, size_t errlen);
int serve_parse_args(int argc, char **argv, serve_config *cfg);

/* serve.c: replies and their waiters, systemd */
void serve_notify_systemd(const char *state);
void serve_send_reply(server *s, const route *r, proto_msg *reply);
void serve_reply_error(server *s, const route *r, proto_error_code code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
waiter *serve_waiter_new(const route *r, proto_op op, bool existing);
void serve_waiters_free(waiter *w);

/* on_jobs.c: job helpers and the job requests */
void serve_apply_progress(job *j, const job_progress *p);
void serve_refresh(server *s, job *j);
void serve_write_status(server *s, job *j, waiter *w, const char *log_line);
void serve_schedule(server *s);
void on_ping(server *s, const route *r);
void serve_reply_submit(server *s, const route *r, const job *j, bool existing);
bool serve_engine_served(const server *s, dust_engine e);
job *serve_create_job(server *s, const char *id, const dust_scene *scene, char *scene_json, const char *name,
                      int64_t priority, double submitted, waiter *w, const char *campaign_id, const char *note,
                      char *err, size_t errlen);
void serve_cancel_job(server *s, job *j, waiter *w);
double serve_submit_estimate(const server *s, const dust_scene *sc);
void on_submit(server *s, const route *r, proto_msg *req);
void on_status(server *s, const route *r, const proto_msg *req);
void on_list(server *s, const route *r, const proto_msg *req);
void on_result(server *s, const route *r, const proto_msg *req);
void on_cancel(server *s, const route *r, const proto_msg *req);

/* on_campaigns.c: the campaigns */
bool serve_more_jobs(server *s);
void serve_read_summary(server *s, job *j);
void on_campaign_submit(server *s, const route *r, proto_msg *req);
void on_campaign_status(server *s, const route *r, const proto_msg *req);
void on_campaign_list(server *s, const route *r);
void on_campaign_cancel(server *s, const route *r, const proto_msg *req);
void serve_campaign_task_done(server *s, const store_task *t);
void serve_recover_campaigns(server *s);

/* on_events.c: the mailbox */
void on_events(server *s);

/* cron.c: signals, retention, the tick */
size_t serve_running_count(const server *s);
void on_signal(server *s);
void serve_purge_finished(server *s);
void serve_cron(server *s);

#endif /* DAEMON_SERVE_INTERNAL_H */
