/*
 * on_events.c -- the mailbox events of `dustdemd serve` (events.h): a store
 * task done (its waiters answered, a purged job's archive, a campaign's
 * task) and a job's end on its executor slot (done, failed, cancelled or
 * queued again).  on_events drains the mailbox; called from the loop in
 * serve_main (serve.c).
 */
#define _GNU_SOURCE

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "serve_internal.h"

#include "log.h"
#include "progress.h"

static void on_store_done(server *s, store_task *t)
{
    s->store_inflight--;
    if (t->campaign[0] != '\0')
        serve_campaign_task_done(s, t);
    waiter *ws = t->waiters;
    t->waiters = NULL;
    job *j = t->op != STORE_ARCHIVE_JOB ? jobs_find(&s->jobs, t->job) : NULL;
    if (j != NULL && j->tasks > 0)
        j->tasks--;
    switch (t->op) {
    case STORE_ARCHIVE_JOB:
        if (t->rc == 0)
            log_msg(LOG_LEVEL_INFO, "job=%s purged: archived in %s", t->job, t->archive_dir);
        else
            log_msg(LOG_LEVEL_ERROR, "job=%s purged from the table, but its folder stays (a restart purges it "
                                     "again): %s", t->job, t->err);
        break;
    case STORE_WRITE_FILE:
        if (t->rc != 0)
            log_msg(LOG_LEVEL_ERROR, "%s/%s: %s", t->dir, t->file_name, t->err);
        break;
    case STORE_CREATE_JOB:
        if (j != NULL)
            j->creating = NULL;
        if (t->rc == 0 && j != NULL) {
            j->persisted = true;
            log_msg(LOG_LEVEL_INFO, "%s", t->log_line != NULL ? t->log_line : "job submitted");
            for (waiter *w = ws; w != NULL; w = w->next)
                serve_reply_submit(s, &w->r, j, w->existing);
            serve_schedule(s);
        } else {
            for (waiter *w = ws; w != NULL; w = w->next)
                serve_reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not store the job: %s", t->err);
            if (j != NULL && j->slot < 0) {
                campaigns_untie(j);
                jobs_remove(&s->jobs, j);
            }
        }
        break;
    case STORE_WRITE_STATUS:
        for (waiter *w = ws; w != NULL; w = w->next) {
            if (t->rc != 0) {
                serve_reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not save the job's status: %s", t->err);
            } else if (j == NULL) {
                serve_reply_error(s, &w->r, PROTO_E_NOT_FOUND, "no job '%s'", t->job);
            } else {
                proto_msg m;
                proto_msg_init(&m, w->op, true);
                snprintf(m.job, sizeof m.job, "%s", j->st.job);
                m.state = j->st.state;
                serve_send_reply(s, &w->r, &m);
            }
        }
        break;
    case STORE_READ_RESULT:
        for (waiter *w = ws; w != NULL; w = w->next) {
            if (t->rc != 0) {
                serve_reply_error(s, &w->r, PROTO_E_INTERNAL, "cannot read the result of job '%s': %s", t->job, t->err);
                continue;
            }
            proto_msg m;
            proto_msg_init(&m, PROTO_OP_RESULT, true);
            snprintf(m.job, sizeof m.job, "%s", t->job);
            m.result_json = t->result_json;
            m.diagnostics_csv = t->diagnostics_csv;
            serve_send_reply(s, &w->r, &m);
            m.result_json = NULL;
            m.diagnostics_csv = NULL;
        }
        break;
    }
    serve_waiters_free(ws);
    store_task_free(t);
}

static void on_worker_end(server *s, const event *ev)
{
    job *j = NULL;
    if (ev->slot >= 0 && ev->slot < executor_count(s->wk)) {
        j = s->slot_job[ev->slot];
        s->slot_job[ev->slot] = NULL;
    }
    if (j == NULL || strcmp(j->st.job, ev->job) != 0)
        j = jobs_find(&s->jobs, ev->job);
    if (j == NULL)
        return;
    j->slot = -1;
    serve_apply_progress(j, &ev->progress);
    j->st.steps_per_s = NAN;
    j->st.eta_s = NAN;
    j->st.eta_decidable_s = NAN;
    bool cancelled = j->st.state == PROTO_STATE_CANCELLED;
    char line[PROTO_TEXT_MAX + PROTO_JOB_ID_MAX + 128];
    switch (ev->end) {
    case WORKER_DONE:
        /* A done end has its result on disk: it wins over a cancel that
         * reached the run after it had finished (the cancel came too late). */
        j->st.state = PROTO_STATE_DONE;
        j->st.finished = progress_unix_now();
        snprintf(j->st.message, sizeof j->st.message, "%.*s%s", cancelled ? PROTO_TEXT_MAX - 64 : PROTO_TEXT_MAX,
                 ev->message, cancelled ? " (cancel too late: the run had already finished)" : "");
        snprintf(line, sizeof line, "job=%s done: %s%s", j->st.job, ev->message,
                 cancelled ? " (the cancel came too late: the run had finished; its result stands)" : "");
        if (cancelled)
            log_msg(LOG_LEVEL_NOTICE, "%s", line);
        break;
    case WORKER_FAILED:
        if (!cancelled) {
            j->st.state = PROTO_STATE_FAILED;
            j->st.finished = progress_unix_now();
            snprintf(j->st.message, sizeof j->st.message, "%s", ev->message);
        }
        snprintf(line, sizeof line, "job=%s failed: %s", j->st.job, ev->message);
        break;
    case WORKER_CANCELLED:
        snprintf(line, sizeof line, "job=%s stopped: %s", j->st.job, ev->message);
        break;
    case WORKER_STOPPED:
        if (!cancelled) {
            j->st.state = PROTO_STATE_QUEUED;
            snprintf(j->st.message, sizeof j->st.message, "%s", ev->message);
        }
        j->resume = true;
        snprintf(line, sizeof line, "job=%s %s", j->st.job, ev->message);
        break;
    }
    log_msg(LOG_LEVEL_DEBUG, "%s", line); /* the worker has logged it (daemon log and job.log) */
    serve_write_status(s, j, NULL, NULL);
    if (j->campaign != NULL && j->st.state == PROTO_STATE_DONE)
        serve_read_summary(s, j);
    serve_schedule(s);
}

void on_events(server *s)
{
    event *list = events_pop_all(s->ev);
    while (list != NULL) {
        event *ev = list;
        list = ev->next;
        switch (ev->kind) {
        case EV_STORE:
            on_store_done(s, ev->task);
            break;
        case EV_CHECKPOINT: {
            job *j = jobs_find(&s->jobs, ev->job);
            if (j != NULL) {
                serve_apply_progress(j, &ev->progress);
                serve_write_status(s, j, NULL, NULL);
            }
            break;
        }
        case EV_WORKER_END:
            on_worker_end(s, ev);
            break;
        }
        events_free(ev);
    }
}
