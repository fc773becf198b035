/*
 * cron.c -- the timed side of `dustdemd serve`: the signals read from the
 * signalfd (TERM/INT begin the stop, a second one exits; USR1 checkpoints;
 * HUP is logged), the retention purge of finished jobs
 * (--retain-finished-count/-seconds, jobs.h), and cron, the loop's tick:
 * status.json of running jobs, the scheduler, the stop and its deadline.
 * Called from the loop in serve_main (serve.c).
 */
#define _GNU_SOURCE

#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include "serve_internal.h"

#include "hold.h"
#include "log.h"
#include "progress.h"
#include "exit_status.h"

/* --------------------------------------------------------- signals, cron */

size_t serve_running_count(const server *s)
{
    size_t n = 0;
    for (int i = 0; i < executor_count(s->wk); i++)
        n += s->slot_job[i] != NULL;
    return n;
}

static void begin_stop(server *s, const char *why)
{
    s->stopping = true;
    s->stop_deadline = progress_now() + s->cfg.stop_timeout;
    size_t n = serve_running_count(s);
    for (int i = 0; i < executor_count(s->wk); i++)
        if (s->slot_job[i] != NULL)
            executor_stop(s->wk, i);
    log_msg(LOG_LEVEL_NOTICE, "%s: stopping; %zu running job%s checkpoint and stop (at most %g s)", why, n,
            n == 1 ? "" : "s", s->cfg.stop_timeout);
    serve_notify_systemd("STOPPING=1\nSTATUS=checkpointing running jobs");
}

void on_signal(server *s)
{
    struct signalfd_siginfo si;
    while (read(s->sigfd, &si, sizeof si) == (ssize_t)sizeof si) {
        int sig = (int)si.ssi_signo;
        if (sig == SIGTERM || sig == SIGINT) {
            if (!s->stopping) {
                begin_stop(s, sig == SIGTERM ? "SIGTERM" : "SIGINT");
            } else {
                log_msg(LOG_LEVEL_WARNING, "second %s while stopping: exiting now; running jobs resume from "
                                           "their previous checkpoint", sig == SIGTERM ? "SIGTERM" : "SIGINT");
                s->done = true;
                s->exit_code = DUSTDEMD_EXIT_SYSTEM;
            }
        } else if (sig == SIGUSR1) {
            log_msg(LOG_LEVEL_NOTICE, "SIGUSR1: checkpointing %zu running job(s)", serve_running_count(s));
            for (int i = 0; i < executor_count(s->wk); i++)
                if (s->slot_job[i] != NULL)
                    executor_checkpoint(s->wk, i);
        } else if (sig == SIGHUP) {
            log_msg(LOG_LEVEL_NOTICE, "SIGHUP: nothing to reload (allowed CURVE keys are read at each connection)");
        }
    }
}

/* ------------------------------------------------------------ retention */

static bool finished_state(proto_job_state st)
{
    return st == PROTO_STATE_DONE || st == PROTO_STATE_FAILED || st == PROTO_STATE_CANCELLED;
}

/* When a job finished, for retention: its finish time, else (a status file
 * without one) its submission. */
static double finished_at(const job *j)
{
    return isfinite(j->st.finished) ? j->st.finished : j->st.submitted;
}

static int by_finished(const void *a, const void *b)
{
    const job *x = *(job *const *)a, *y = *(job *const *)b;
    double fx = finished_at(x), fy = finished_at(y);
    if (fx != fy)
        return fx < fy ? -1 : 1;
    return strcmp(x->st.job, y->st.job);
}

/* Purges the finished jobs beyond --retain-finished-count or older than
 * --retain-finished-seconds: out of the table now, their folders moved to
 * STATE/archive/<id>/ by the store (a restart no longer loads them).  A job
 * of a campaign is never purged (its campaign's status, report and restart
 * read it), nor one with a store task in flight (a status write, a result
 * read) or still on a worker: those go at a later pass. */
void serve_purge_finished(server *s)
{
    if (s->cfg.retain_count <= 0 && !(s->cfg.retain_seconds > 0))
        return;
    size_t n = 0;
    for (size_t i = 0; i < s->jobs.n; i++)
        n += finished_state(s->jobs.v[i]->st.state) && s->jobs.v[i]->campaign == NULL;
    size_t over = s->cfg.retain_count > 0 && n > (size_t)s->cfg.retain_count ? n - (size_t)s->cfg.retain_count : 0;
    double now = progress_unix_now(), cutoff = s->cfg.retain_seconds > 0 ? now - s->cfg.retain_seconds : -INFINITY;
    job **fin = NULL;
    if (over > 0) { /* the longest finished first */
        fin = malloc((n + 1) * sizeof *fin);
        if (fin == NULL) {
            log_msg(LOG_LEVEL_WARNING, "retention: out of memory; trying again later");
            return;
        }
        size_t k = 0;
        for (size_t i = 0; i < s->jobs.n; i++)
            if (finished_state(s->jobs.v[i]->st.state) && s->jobs.v[i]->campaign == NULL)
                fin[k++] = s->jobs.v[i];
        qsort(fin, n, sizeof *fin, by_finished);
        for (size_t k2 = 0; k2 < over; k2++)
            fin[k2]->doomed = true; /* wanted; whether it can go now is looked at below */
    }
    size_t purged = 0, busy = 0;
    for (size_t i = 0; i < s->jobs.n; i++) {
        job *j = s->jobs.v[i];
        bool want = j->doomed || (finished_state(j->st.state) && j->campaign == NULL && finished_at(j) < cutoff);
        j->doomed = false;
        if (!want || j->campaign != NULL || !finished_state(j->st.state))
            continue;
        if (j->slot >= 0 || j->tasks > 0 || j->creating != NULL || !j->persisted) {
            busy++;
            continue;
        }
        store_task *t = store_task_new(STORE_ARCHIVE_JOB, j->dir, j->st.job);
        if (t == NULL)
            break;
        size_t need = strlen(s->cfg.state) + strlen(j->st.job) + 16;
        t->archive_dir = malloc(need);
        if (t->archive_dir == NULL) {
            store_task_free(t);
            break;
        }
        snprintf(t->archive_dir, need, "%s/archive/%s", s->cfg.state, j->st.job);
        store_push(s->st, t);
        s->store_inflight++;
        if (j->st.state == PROTO_STATE_CANCELLED)
            executor_forget(s->wk, j->st.job, j->dir);
        log_msg(LOG_LEVEL_DEBUG, "job=%s purged (%s, finished %.0f s ago)", j->st.job, proto_state_name(j->st.state),
                now - finished_at(j));
        j->doomed = true;
        purged++;
    }
    free(fin);
    if (purged > 0) {
        jobs_remove_marked(&s->jobs);
        log_msg(LOG_LEVEL_INFO, "retention: %zu finished job(s) purged to %s/archive%s", purged, s->cfg.state,
                busy > 0 ? " (more once their writes end)" : "");
    }
}

void serve_cron(server *s)
{
    double now = progress_now();
    if (now >= s->next_purge) {
        s->next_purge = now + 1.0;
        serve_purge_finished(s);
    }
    if (now >= s->next_status) {
        s->next_status = now + s->cfg.status_every;
        for (int i = 0; i < executor_count(s->wk); i++) {
            job *j = s->slot_job[i];
            if (j != NULL && j->st.state == PROTO_STATE_RUNNING) {
                serve_refresh(s, j);
                serve_write_status(s, j, NULL, NULL);
            }
        }
        serve_schedule(s);
    }
    if (!s->stopping)
        return;
    if (serve_running_count(s) == 0 && s->store_inflight == 0) {
        log_msg(LOG_LEVEL_NOTICE, "stopped cleanly (%" PRIu64 " requests served, %" PRIu64 " refused)", s->requests,
                s->bad_requests);
        s->done = true;
        s->exit_code = DUSTDEMD_EXIT_OK;
    } else if (now >= s->stop_deadline) {
        log_msg(LOG_LEVEL_ERROR,
                "stop timeout (%g s): exiting with %zu job(s) still running; they resume from "
                "their previous checkpoint",
                s->cfg.stop_timeout, serve_running_count(s));
        s->done = true;
        s->exit_code = DUSTDEMD_EXIT_SYSTEM;
    } else if (now >= s->next_extend) {
        s->next_extend = now + 5.0;
        char msg[96];
        snprintf(msg, sizeof msg, "EXTEND_TIMEOUT_USEC=%.0f", 1e6 * (s->stop_deadline - now + 10.0));
        serve_notify_systemd(msg);
    }
}
