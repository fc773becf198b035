/*
 * on_campaigns.c -- the campaigns of `dustdemd serve`: the handlers of
 * campaign_submit, campaign_status, campaign_list and campaign_cancel
 * (proto/PROTOCOL.md, docs/campaigns.md), the creation of a campaign's jobs
 * a chunk per turn of the loop (ensure_jobs), its files written through the
 * store, what a finished store task means for its campaign, and the
 * campaigns' recovery after a restart.  The campaign table itself is
 * campaigns.h.  Used by serve.c (dispatch, the loop, start-up) and
 * on_events.c.
 */
#define _GNU_SOURCE

#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "serve_internal.h"

#include "json.h"
#include "log.h"
#include "particles.h"
#include "progress.h"

#define SERVE_CREATE_CHUNK 256 /* campaign jobs created per turn of the loop */

/* Answers the requests that waited for a campaign's store tasks. */
static void campaign_reply(server *s, campaign *c)
{
    waiter *ws = c->waiters;
    c->waiters = NULL;
    for (waiter *w = ws; w != NULL; w = w->next) {
        if (c->error[0] != '\0') {
            if (w->op == PROTO_OP_CAMPAIGN_CANCEL)
                serve_reply_error(s, &w->r, PROTO_E_INTERNAL,
                                  "the daemon could not store campaign '%s': %s (its jobs are "
                                  "cancelled; cancel it again to record the cancel)",
                                  c->def->name, c->error);
            else
                serve_reply_error(s, &w->r, PROTO_E_INTERNAL,
                                  "the daemon could not store campaign '%s': %s (submit it "
                                  "again to finish)",
                                  c->def->name, c->error);
            continue;
        }
        proto_msg m;
        proto_msg_init(&m, w->op, true);
        snprintf(m.campaign, sizeof m.campaign, "%s", c->def->name);
        m.state = campaigns_state(c);
        m.existing = w->existing;
        m.n_campaign_runs = (int64_t)c->def->n_runs;
        for (size_t i = 0; i < c->def->n_runs; i++)
            m.cancelled += search_run_chosen(c, i) && campaigns_run_state(c, i) == PROTO_STATE_CANCELLED;
        serve_send_reply(s, &w->r, &m);
    }
    serve_waiters_free(ws);
}

/* A campaign file (campaign.json, state.json) through the store. */
static void write_campaign_file(server *s, campaign *c, const char *name, char *data)
{
    store_task *t = data != NULL ? store_task_new(STORE_WRITE_FILE, c->dir, c->def->name) : NULL;
    if (t == NULL) {
        free(data);
        if (c->error[0] == '\0')
            snprintf(c->error, sizeof c->error, "out of memory writing %s", name);
        return;
    }
    snprintf(t->file_name, sizeof t->file_name, "%s", name);
    snprintf(t->campaign, sizeof t->campaign, "%s", c->def->name);
    t->data = data;
    c->pending++;
    store_push(s->st, t);
    s->store_inflight++;
}

/* campaign.json and state.json of a new campaign (again after a failure). */
static void store_campaign(server *s, campaign *c)
{
    size_t tl = strlen(c->def->text);
    char *text = malloc(tl + 2);
    if (text != NULL) {
        memcpy(text, c->def->text, tl);
        memcpy(text + tl, "\n", 2);
    }
    write_campaign_file(s, c, "campaign.json", text);
    write_campaign_file(s, c, "state.json", campaigns_state_json(c));
    c->stored = c->error[0] == '\0'; /* confirmed, or undone, when the writes end */
}

/* "size-study p07 r2: radius_over_r1=30 relative_velocity=1.2589" (a label). */
static void run_name(const campaign *c, size_t i, char *buf, size_t cap)
{
    const proto_campaign_run *r = &c->def->runs[i];
    size_t n = (size_t)snprintf(buf, cap, "%s p%zu r%u:", c->def->name, r->point, r->run);
    for (size_t k = 0; k < c->def->n_keys && n < cap; k++) {
        const char *path = c->def->keys[k].path, *dot = strrchr(path, '.');
        double v = proto_campaign_number(c->def, r->point, k);
        char num[40];
        const char *text = isnan(v) ? proto_campaign_value(c->def, r->point, k)
                                    : proto_json_format_double(num, sizeof num, v);
        int w = snprintf(buf + n, cap - n, " %s=%s", dot ? dot + 1 : path, text);
        n += w > 0 ? (size_t)w : 0;
    }
}

/* Ties or creates the job of every run that has none (all at submission;
 * only the missing ones on a repeated submit or after a restart).  The
 * reply to a submit does not wait for the job folders: once campaign.json
 * is on disk the campaign is safe, since a restart creates the jobs still
 * missing from it (serve_recover_campaigns); a job folder that cannot be written
 * is logged and its run waits for that.  The folders go to the store's
 * bulk lane (serve_create_job), written in groups behind every other write. */
static void ensure_jobs(server *s, campaign *c)
{
    if (c->search != NULL) { /* a threshold search makes its jobs as it chooses them */
        search_advance(s, c, true);
        return;
    }
    /* in the order the runs are to run (round, then cost): each job is
     * scheduled as soon as its folder is written, so the first written must
     * be the first due */
    if (c->create_order == NULL) {
        c->create_order = campaigns_order(c);
        c->create_at = c->create_made = 0;
        if (c->create_order == NULL) {
            if (c->error[0] == '\0')
                snprintf(c->error, sizeof c->error, "out of memory");
            return;
        }
    }
    /* a chunk per call, so that a campaign of 10 000 runs does not hold the loop for seconds: the loop
     * calls again at once (serve_more_jobs) until every run has its job */
    size_t made = 0;
    while (c->create_at < c->def->n_runs && made < SERVE_CREATE_CHUNK && !c->cancelled && !s->stopping) {
        size_t i = c->create_order[c->create_at++];
        if (c->jobs[i] != NULL)
            continue;
        const proto_campaign_run *r = &c->def->runs[i];
        job *j = jobs_find(&s->jobs, r->id);
        if (j != NULL) {
            if (j->scene_json != NULL && strcmp(j->scene_json, r->scene_json) == 0)
                campaigns_tie(c, i, j);
            else
                log_msg(LOG_LEVEL_WARNING, "campaign=%s: job %s holds another scene; the run has no job",
                        c->def->name, r->id);
            continue;
        }
        char name[PROTO_NAME_MAX + 1], err[PROTO_TEXT_MAX], note[96];
        run_name(c, i, name, sizeof name);
        snprintf(note, sizeof note, "campaign %s, run %zu of %zu", c->def->name, i + 1, c->def->n_runs);
        char *text = strdup(r->scene_json);
        j = text != NULL ? serve_create_job(s, r->id, &r->scene, text, name, c->priority, c->submitted, NULL,
                                            c->def->name, note, err, sizeof err)
                         : NULL;
        made++;
        if (j == NULL) {
            if (c->error[0] == '\0')
                snprintf(c->error, sizeof c->error, "job %s: %.400s", r->id, text != NULL ? err : "out of memory");
            continue;
        }
        campaigns_tie(c, i, j);
        c->create_made++;
    }
    if (c->create_at < c->def->n_runs && !c->cancelled && !s->stopping)
        return; /* more at the next turn of the loop */
    /* the pass is over (or cut short: a cancel, a stop; a restart creates what is missing) */
    free(c->create_order);
    c->create_order = NULL;
    if (c->create_made > 0)
        log_msg(LOG_LEVEL_INFO, "campaign=%s: %zu job%s created", c->def->name, c->create_made,
                c->create_made == 1 ? "" : "s");
}

/* Goes on creating the jobs of campaigns that still lack some (a chunk
 * each); whether any is left for the next turn. */
bool serve_more_jobs(server *s)
{
    bool left = false;
    for (size_t i = 0; i < s->camps.n; i++) {
        campaign *c = s->camps.v[i];
        if (c->search != NULL)
            left |= search_advance(s, c, false); /* a search's groups whose runs ended are planned again */
        if (c->create_order == NULL)
            continue;
        ensure_jobs(s, c);
        left |= c->create_order != NULL;
    }
    return left;
}

/* Asks the store for the numbers of a done campaign job's result. */
void serve_read_summary(server *s, job *j)
{
    store_task *t = store_task_new(STORE_READ_RESULT, j->dir, j->st.job);
    if (t == NULL)
        return;
    snprintf(t->campaign, sizeof t->campaign, "%s", j->campaign->def->name);
    j->tasks++;
    store_push(s->st, t);
    s->store_inflight++;
}

void on_campaign_submit(server *s, const route *r, proto_msg *req)
{
    if (s->stopping) {
        serve_reply_error(s, r, PROTO_E_SHUTTING_DOWN,
                          "the daemon is stopping and takes no new campaigns; submit again later");
        return;
    }
    proto_campaign *def = req->definition;
    campaign *c = campaigns_find(&s->camps, def->name);
    if (c != NULL) {
        if (strcmp(c->def->text, def->text) != 0) {
            serve_reply_error(s, r, PROTO_E_CONFLICT,
                              "campaign '%s' exists with another definition; submit this one "
                              "under another name",
                              def->name);
            return;
        }
        waiter *w = serve_waiter_new(r, PROTO_OP_CAMPAIGN_SUBMIT, true);
        if (w == NULL) {
            serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
            return;
        }
        w->next = c->waiters;
        c->waiters = w;
        if (c->pending == 0) {
            c->error[0] = '\0';
            if (!c->stored)
                store_campaign(s, c);
            if (!c->cancelled)
                ensure_jobs(s, c);
            if (c->pending == 0)
                campaign_reply(s, c);
        }
        return;
    }
    /* every check before anything is created */
    proto_error_code code = PROTO_E_INTERNAL;
    char serr[PROTO_TEXT_MAX];
    if (def->search.on && search_check_submit(s, def, &code, serr, sizeof serr) != 0) {
        serve_reply_error(s, r, code, "%s", serr);
        return;
    }
    size_t fresh = 0;
    for (size_t i = 0; !def->search.on && i < def->n_runs; i++) {
        const proto_campaign_run *run = &def->runs[i];
        job *j = jobs_find(&s->jobs, run->id);
        if (j != NULL && (j->scene_json == NULL || strcmp(j->scene_json, run->scene_json) != 0)) {
            serve_reply_error(s, r, PROTO_E_CONFLICT, "job id '%s' (run %zu of the campaign) is taken by another scene",
                              run->id, i);
            return;
        }
        fresh += j == NULL;
        if (!serve_engine_served(s, run->scene.engine)) {
            serve_reply_error(
                s, r, PROTO_E_INVALID_SCENE,
                "run %s: engine: the scene asks for the %s engine, but this server runs only: %s (dustdemd "
                "serve --engines)",
                run->id, dust_engine_name(run->scene.engine), s->cfg.engines);
            return;
        }
        char perr[PROTO_TEXT_MAX];
        if (particles_refuse_paths(&run->scene, perr, sizeof perr) != 0) {
            serve_reply_error(s, r, PROTO_E_INVALID_SCENE, "run %s (run %zu of the campaign): scene refused: %s",
                              run->id, i, perr);
            return;
        }
        double est = serve_submit_estimate(s, &run->scene);
        if (est > (double)s->cfg.max_particles) {
            serve_reply_error(s, r, PROTO_E_LIMIT,
                              "run %s has about %.0f particles, more than this daemon's limit of %d "
                              "(max-particles)",
                              run->id, est, s->cfg.max_particles);
            return;
        }
    }
    size_t queued = jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    if (queued + fresh > (size_t)s->cfg.max_queued) {
        serve_reply_error(s, r, PROTO_E_LIMIT,
                          "the campaign's %zu new jobs would make %zu queued, more than max-queued %d", fresh,
                          queued + fresh, s->cfg.max_queued);
        return;
    }
    waiter *w = serve_waiter_new(r, PROTO_OP_CAMPAIGN_SUBMIT, false);
    req->definition = NULL; /* the campaign owns it now (or campaigns_add destroyed it) */
    c = w != NULL ? campaigns_add(&s->camps, def, progress_unix_now(), req->priority) : NULL;
    if (c == NULL) {
        if (w == NULL)
            proto_campaign_destroy(&def);
        free(w);
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    c->waiters = w;
    store_campaign(s, c);
    ensure_jobs(s, c);
    log_msg(LOG_LEVEL_NOTICE, "campaign=%s submitted: %zu runs (%zu points x %zu), priority %" PRId64, c->def->name,
            c->def->n_runs, c->def->n_points, c->def->runs_per_point, c->priority);
    if (c->pending == 0)
        campaign_reply(s, c);
}

void on_campaign_status(server *s, const route *r, const proto_msg *req)
{
    campaign *c = campaigns_find(&s->camps, req->campaign);
    if (c == NULL) {
        serve_reply_error(s, r, PROTO_E_NOT_FOUND, "no campaign '%s'", req->campaign);
        return;
    }
    for (size_t i = 0; i < c->def->n_runs; i++)
        if (c->jobs[i] != NULL)
            serve_refresh(s, c->jobs[i]);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_CAMPAIGN_STATUS, true);
    if (campaigns_status(c, &s->jobs, executor_count(s->wk), &m) != 0) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    snprintf(m.campaign, sizeof m.campaign, "%s", c->def->name);
    m.state = campaigns_state(c);
    m.submitted = c->submitted;
    m.definition = c->def; /* lent: sent as its canonical text */
    serve_send_reply(s, r, &m);
    m.definition = NULL;
    proto_msg_free(&m);
}

void on_campaign_list(server *s, const route *r)
{
    proto_campaign_summary *all = calloc(s->camps.n + 1, sizeof *all);
    if (all == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    size_t n = s->camps.n < PROTO_MAX_JOBS ? s->camps.n : PROTO_MAX_JOBS;
    for (size_t k = 0; k < n; k++)
        campaigns_summary(s->camps.v[s->camps.n - 1 - k], &all[k]);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_CAMPAIGN_LIST, true);
    m.campaigns = all;
    m.n_campaigns = n;
    serve_send_reply(s, r, &m);
    proto_msg_free(&m);
}

void on_campaign_cancel(server *s, const route *r, const proto_msg *req)
{
    campaign *c = campaigns_find(&s->camps, req->campaign);
    if (c == NULL) {
        serve_reply_error(s, r, PROTO_E_NOT_FOUND, "no campaign '%s'", req->campaign);
        return;
    }
    if (!c->cancelled && campaigns_state(c) == PROTO_STATE_DONE) {
        serve_reply_error(s, r, PROTO_E_CONFLICT,
                          "campaign '%s' has already ended (every run done, failed or cancelled)", c->def->name);
        return;
    }
    waiter *w = serve_waiter_new(r, PROTO_OP_CAMPAIGN_CANCEL, false);
    if (w == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    w->next = c->waiters;
    c->waiters = w;
    /* state.json first: the reply waits for it alone, and a restart cancels again whatever job of a
     * cancelled campaign is still queued (serve_recover_campaigns), so the jobs' own status files may follow.
     * A new store forgets the error of the last one (the reply tells of this one's); a campaign whose
     * last write failed (not stored) is written whole again, so a retried cancel records itself. */
    bool first = !c->cancelled;
    c->cancelled = true;
    if (c->pending == 0)
        c->error[0] = '\0';
    if (!c->stored)
        store_campaign(s, c);
    else if (first)
        write_campaign_file(s, c, "state.json", campaigns_state_json(c));
    size_t n = 0;
    for (size_t i = 0; i < c->def->n_runs; i++) {
        job *j = c->jobs[i];
        if (j != NULL && (j->st.state == PROTO_STATE_QUEUED || j->st.state == PROTO_STATE_RUNNING)) {
            serve_cancel_job(s, j, NULL);
            n++;
        }
    }
    if (first || n > 0)
        log_msg(LOG_LEVEL_NOTICE, "campaign=%s cancelled: %zu job(s) stopped or dequeued", c->def->name, n);
    if (c->pending == 0)
        campaign_reply(s, c);
}

/* What a finished store task means for its campaign. */
void serve_campaign_task_done(server *s, const store_task *t)
{
    campaign *c = campaigns_find(&s->camps, t->campaign);
    if (c == NULL)
        return;
    if (t->op == STORE_READ_RESULT) {
        job *j = jobs_find(&s->jobs, t->job);
        if (t->rc == 0 && j != NULL && j->campaign == c) {
            campaign_result *res = &c->results[j->run_index];
            res->known = true;
            res->n_largest = t->summary.n_largest;
            res->f_gro = t->summary.f_gro;
            snprintf(res->outcome, sizeof res->outcome, "%s", t->summary.outcome);
        } else if (t->rc != 0) {
            if (j != NULL && j->campaign == c)
                c->results[j->run_index].unreadable = true;
            log_msg(LOG_LEVEL_WARNING, "campaign=%s: the result of %s cannot be read: %s", c->def->name, t->job,
                    t->err);
        }
        return;
    }
    if (t->op == STORE_CREATE_JOB) {
        job *j = jobs_find(&s->jobs, t->job);
        if (t->rc != 0 && j != NULL) {
            campaigns_untie(j);
            log_msg(LOG_LEVEL_ERROR, "campaign=%s: job %s not created (%s); submit the campaign again, or restart "
                                     "the daemon, to create it",
                    c->def->name, t->job, t->err);
        }
        return;
    }
    if (t->op != STORE_WRITE_FILE && t->op != STORE_WRITE_STATUS)
        return;
    if (t->rc != 0) {
        c->stored = false;
        if (c->error[0] == '\0')
            snprintf(c->error, sizeof c->error, "%s", t->err);
    }
    if (c->pending > 0 && --c->pending == 0)
        campaign_reply(s, c);
}

/* After a restart: the jobs campaigns still lack are created, those of
 * cancelled campaigns still queued are cancelled, and the results of done
 * jobs read for the status. */
void serve_recover_campaigns(server *s)
{
    for (size_t i = 0; i < s->camps.n; i++) {
        campaign *c = s->camps.v[i];
        if (!c->cancelled)
            ensure_jobs(s, c);
        for (size_t k = 0; c->cancelled && k < c->def->n_runs; k++)
            if (c->jobs[k] != NULL && c->jobs[k]->st.state == PROTO_STATE_QUEUED)
                serve_cancel_job(s, c->jobs[k], NULL); /* cancelled before its status file was written */
        for (size_t k = 0; k < c->def->n_runs; k++)
            if (c->jobs[k] != NULL && c->jobs[k]->st.state == PROTO_STATE_DONE)
                serve_read_summary(s, c->jobs[k]);
    }
}
