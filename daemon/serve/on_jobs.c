/*
 * on_jobs.c -- the jobs of `dustdemd serve`: the job helpers (a worker's
 * progress into a job's status, status.json writes through the store,
 * starting a job on a slot, the scheduler, creating and cancelling a job)
 * and the handlers of the job requests ping, submit, status, list, result
 * and cancel (proto/PROTOCOL.md).  Dispatched from handle_one (serve.c);
 * the helpers are also used by on_campaigns.c, on_events.c and cron.c.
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

#include "log.h"
#include "particles.h"
#include "progress.h"

/* --------------------------------------------------------- job helpers */

/* Copies a worker's snapshot into the job's status. */
void serve_apply_progress(job *j, const job_progress *p)
{
    if (!p->built)
        return;
    proto_job_status *st = &j->st;
    st->n_particles = p->n_particles;
    st->step = p->step;
    st->max_steps = p->max_steps;
    st->time = p->time;
    if (p->max_time > 0)
        st->max_time = p->max_time;
    double f = st->max_time > 0 ? st->time / st->max_time : 0.0;
    st->fraction = f < 0 ? 0 : (f > 1 ? 1 : f);
    st->steps_per_s = p->steps_per_s;
    st->eta_s = p->eta_s;
    st->decidable_step = p->decidable_step;
    st->decidable_time = p->decidable_time;
    st->eta_decidable_s = p->eta_decidable_s;
    st->contacts = p->contacts;
    st->n_largest = p->n_largest;
    if (p->checkpoint_step != PROTO_NONE) {
        st->checkpoint_step = p->checkpoint_step;
        st->checkpoint_time = p->checkpoint_time;
    }
    st->resumed_step = p->resumed_step;
    st->wall_seconds = p->wall_seconds;
    if (p->note[0] != '\0')
        snprintf(st->message, sizeof st->message, "%s", p->note);
}

void serve_refresh(server *s, job *j)
{
    job_progress p;
    if (j->slot >= 0 && executor_progress(s->wk, j->slot, &p))
        serve_apply_progress(j, &p);
}

/* Queues a status.json write (with an optional waiter and log line). */
void serve_write_status(server *s, job *j, waiter *w, const char *log_line)
{
    char err[512];
    char *text = jobs_status_json(j, err, sizeof err);
    store_task *t = text != NULL ? store_task_new(STORE_WRITE_STATUS, j->dir, j->st.job) : NULL;
    if (t == NULL) {
        log_msg(LOG_LEVEL_ERROR, "job=%s cannot write its status: %s", j->st.job, text == NULL ? err : "out of memory");
        free(text);
        if (w != NULL)
            serve_reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not save the job's status");
        serve_waiters_free(w);
        return;
    }
    t->status_json = text;
    t->log_line = log_line != NULL ? strdup(log_line) : NULL;
    t->waiters = w;
    if (j->creating != NULL)
        store_promote(s->st, j->creating); /* its folder first, and soon (store.h) */
    j->tasks++;
    store_push(s->st, t);
    s->store_inflight++;
}

static void start_job(server *s, int slot, job *j)
{
    worker_job wj;
    memset(&wj, 0, sizeof wj);
    snprintf(wj.job, sizeof wj.job, "%s", j->st.job);
    snprintf(wj.dir, sizeof wj.dir, "%s", j->dir);
    wj.scene = j->scene;
    wj.run = j->run;
    wj.threads = s->cfg.threads_per_job;
    wj.resume = j->resume;
    wj.checkpoint_every_s = s->cfg.checkpoint_every;
    wj.checkpoint_keep = s->cfg.checkpoint_keep;
    wj.wall_before = j->st.wall_seconds;
    final_policy_parse(s->cfg.keep_finished, &wj.keep_finished);
    wj.max_particles = s->cfg.max_particles;
    wj.measured_rate = jobs_measured_rate(&s->jobs, &wj.measured_on); /* the Slurm executor's auto time limit */
    char err[256];
    if (executor_start(s->wk, slot, &wj, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "job=%s cannot start: %s", j->st.job, err);
        return;
    }
    j->slot = slot;
    s->slot_job[slot] = j;
    j->resume = true; /* from now on a restart looks for checkpoints */
    j->st.state = PROTO_STATE_RUNNING;
    if (isnan(j->st.started))
        j->st.started = progress_unix_now();
    j->st.message[0] = '\0';
    char line[128];
    snprintf(line, sizeof line, "job=%s running (%s executor, slot %d)", j->st.job, executor_kind(s->wk), slot);
    log_msg(LOG_LEVEL_INFO, "%s", line);
    serve_write_status(s, j, NULL, line);
}

void serve_schedule(server *s)
{
    if (s->stopping)
        return;
    for (int i = 0; i < executor_count(s->wk); i++) {
        if (s->slot_job[i] != NULL)
            continue;
        job *j = jobs_next(&s->jobs);
        if (j == NULL)
            return;
        start_job(s, i, j);
        if (j->slot < 0)
            return; /* could not start: try again at the next tick */
    }
}

/* ------------------------------------------------------------ handlers */

void on_ping(server *s, const route *r)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_PING, true);
    snprintf(m.version, sizeof m.version, "%s", DUST_VERSION);
    m.uptime = progress_now() - s->t_start;
    m.workers = executor_count(s->wk);
    m.threads_per_job = s->cfg.threads_per_job;
    m.running = (int64_t)jobs_count(&s->jobs, PROTO_STATE_RUNNING);
    m.queued = (int64_t)jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    m.jobs_total = (int64_t)s->jobs.n;
    m.max_queued = s->cfg.max_queued;
    m.max_particles = s->cfg.max_particles;
    serve_send_reply(s, r, &m);
}

void serve_reply_submit(server *s, const route *r, const job *j, bool existing)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_SUBMIT, true);
    snprintf(m.job, sizeof m.job, "%s", j->st.job);
    m.existing = existing;
    m.state = j->st.state;
    serve_send_reply(s, r, &m);
}

/* 12 characters of [a-z0-9] from the kernel's random source. */
static void new_job_id(const jobs *js, char *id, size_t cap)
{
    do
        jobs_random_token(id, cap < 13 ? cap : 13);
    while (jobs_find(js, id) != NULL);
}

/* Creates a queued job: in the table at once, its folder through the store
 * (it is scheduled once that is on disk).  Takes scene_json (freed on
 * failure); w (may be NULL) is answered when the folder is written; a
 * campaign job names its campaign, so that the campaign learns of it too.
 * NULL with err on failure. */
/* Whether jobs here may ask for engine e (--engines). */
bool serve_engine_served(const server *s, dust_engine e)
{
    return (unsigned)e < 32 && (s->cfg.engine_mask & (1u << e)) != 0;
}

job *serve_create_job(server *s, const char *id, const dust_scene *scene, char *scene_json, const char *name,
                      int64_t priority, double submitted, waiter *w, const char *campaign_id, const char *note,
                      char *err, size_t errlen)
{
    proto_run_options run = proto_run_options_default();
    dust_scene check, resolved = *scene;
    if (proto_scene_parse_run(scene_json, strlen(scene_json), &check, &run, err, errlen) != DUST_OK ||
        dust_scene_resolve(&resolved, err, errlen) != DUST_OK) {
        free(scene_json);
        return NULL;
    }
    char *scene_copy = strdup(scene_json);
    store_task *t = scene_copy != NULL ? store_task_new(STORE_CREATE_JOB, "", id) : NULL;
    job *j = t != NULL ? jobs_add(&s->jobs, id, scene, scene_json, &run) : NULL;
    if (j == NULL) {
        free(scene_copy);
        store_task_free(t);
        free(scene_json);
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    snprintf(j->st.name, sizeof j->st.name, "%s", name);
    j->st.priority = priority;
    j->st.submitted = submitted;
    /* unknown (0) until the job runs when its target is read from a file (dust_scene_resolve) */
    j->st.max_time = isfinite(resolved.stop.max_time) ? resolved.stop.max_time : 0.0;
    j->st.state = PROTO_STATE_QUEUED;
    j->st.n_particles = PROTO_NONE;
    t->status_json = jobs_status_json(j, err, errlen);
    if (t->status_json == NULL) {
        log_msg(LOG_LEVEL_ERROR, "job=%s cannot encode its status: %s", id, err);
        store_task_free(t);
        jobs_remove(&s->jobs, j);
        free(scene_copy);
        snprintf(err, errlen, "the daemon could not encode the job's status");
        return NULL;
    }
    snprintf(t->dir, sizeof t->dir, "%s", j->dir);
    snprintf(t->campaign, sizeof t->campaign, "%s", campaign_id);
    t->scene_json = scene_copy;
    char line[PROTO_NAME_MAX + 256];
    snprintf(line, sizeof line, "job=%s submitted (name '%s', priority %" PRId64 ", %s)", id, j->st.name,
             j->st.priority, note);
    t->log_line = strdup(line);
    t->waiters = w;
    j->creating = t;
    j->tasks++;
    if (campaign_id[0] != '\0')
        store_push_bulk(s->st, t); /* a campaign's folders: behind every other write (store.h) */
    else
        store_push(s->st, t);
    s->store_inflight++;
    return j;
}

/* Cancels a queued or running job; w (may be NULL) is answered once its
 * status is written. */
void serve_cancel_job(server *s, job *j, waiter *w)
{
    serve_refresh(s, j);
    if (j->slot >= 0)
        executor_cancel(s->wk, j->slot);
    else /* queued: slurm still cancels a Slurm job of it (left running while the daemon was down) */
        executor_forget(s->wk, j->st.job, j->dir);
    j->st.state = PROTO_STATE_CANCELLED;
    j->st.finished = progress_unix_now();
    j->st.steps_per_s = NAN;
    j->st.eta_s = NAN;
    j->st.eta_decidable_s = NAN;
    snprintf(j->st.message, sizeof j->st.message, "cancelled at step %" PRId64, j->st.step);
    char line[128];
    snprintf(line, sizeof line, "job=%s cancelled at step %" PRId64, j->st.job, j->st.step);
    log_msg(LOG_LEVEL_INFO, "%s", line);
    serve_write_status(s, j, w, line);
}

/* The particles a "job" remnant brings, from what this server knows of the
 * source job: its N once built (a final state has the N it started with),
 * for "select": "largest" the N_lar of a done job; NaN when unknown (the
 * run checks N once built, particles_check_limit). */
static double remnant_n(const server *s, const dust_aggregate_params *p)
{
    const job *src = p->job[0] != '\0' ? jobs_find(&s->jobs, p->job) : NULL;
    if (src == NULL || src->st.n_particles <= 0)
        return NAN;
    if (p->select != DUST_SELECT_LARGEST)
        return (double)src->st.n_particles;
    if (src->st.state == PROTO_STATE_DONE && src->st.n_largest > 0 && src->st.n_largest <= src->st.n_particles)
        return (double)src->st.n_largest;
    return NAN;
}

/* The submit-time particle estimate, "job" remnants included. */
double serve_submit_estimate(const server *s, const dust_scene *sc)
{
    double file_n[2] = {NAN, NAN};
    for (int k = 0; sc->kind == DUST_SETUP_COLLISION && k < 2; k++) {
        const dust_aggregate_params *p = dust_scene_aggregate(sc, k);
        if (dust_aggregate_needs_file(p))
            file_n[k] = remnant_n(s, p);
    }
    return dust_scene_particle_estimate_files(sc, file_n);
}

void on_submit(server *s, const route *r, proto_msg *req)
{
    if (s->stopping) {
        serve_reply_error(s, r, PROTO_E_SHUTTING_DOWN,
                          "the daemon is stopping and takes no new jobs; submit again later");
        return;
    }
    char id[PROTO_JOB_ID_MAX + 1];
    if (req->job[0] != '\0')
        snprintf(id, sizeof id, "%s", req->job);
    else
        new_job_id(&s->jobs, id, sizeof id);

    job *j = jobs_find(&s->jobs, id);
    if (j != NULL) {
        if (j->scene_json == NULL || req->scene_json == NULL || strcmp(j->scene_json, req->scene_json) != 0) {
            serve_reply_error(s, r, PROTO_E_CONFLICT, "job id '%s' is taken by another scene", id);
            return;
        }
        if (j->creating != NULL) {
            waiter *w = serve_waiter_new(r, PROTO_OP_SUBMIT, true);
            if (w == NULL) {
                serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
                return;
            }
            w->next = j->creating->waiters;
            j->creating->waiters = w;
            store_promote(s->st, j->creating); /* a run of a campaign being written: answer soon */
            return;
        }
        serve_reply_submit(s, r, j, true);
        return;
    }
    size_t queued = jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    if (queued >= (size_t)s->cfg.max_queued) {
        serve_reply_error(s, r, PROTO_E_LIMIT, "the queue is full: %zu jobs are queued (max-queued %d)", queued,
                          s->cfg.max_queued);
        return;
    }
    char err[PROTO_TEXT_MAX];
    /* the server reads no file a scene names, whatever runs the job */
    if (particles_refuse_paths(&req->scene, err, sizeof err) != 0) {
        serve_reply_error(s, r, PROTO_E_INVALID_SCENE, "scene refused: %s", err);
        return;
    }
    double est = serve_submit_estimate(s, &req->scene);
    if (est > (double)s->cfg.max_particles) {
        serve_reply_error(s, r, PROTO_E_LIMIT,
                          "the scene has about %.0f particles, more than this daemon's limit of %d "
                          "(max-particles)",
                          est, s->cfg.max_particles);
        return;
    }
    dust_scene resolved = req->scene;
    dust_status ds = dust_scene_resolve(&resolved, err, sizeof err);
    if (ds != DUST_OK) {
        serve_reply_error(s, r, PROTO_E_INVALID_SCENE, "scene refused (%s): %s", dust_strerror(ds), err);
        return;
    }
    if (!serve_engine_served(s, resolved.engine)) {
        serve_reply_error(s, r, PROTO_E_INVALID_SCENE,
                          "engine: the scene asks for the %s engine, but this server runs only: %s (dustdemd serve "
                          "--engines)",
                          dust_engine_name(resolved.engine), s->cfg.engines);
        return;
    }
    if (req->scene_json == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "the daemon could not re-read the scene");
        return;
    }
    waiter *w = serve_waiter_new(r, PROTO_OP_SUBMIT, false);
    if (w == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    char *scene_json = req->scene_json;
    req->scene_json = NULL; /* the job owns it now */
    char extra[64];
    snprintf(extra, sizeof extra, "about %.0f particles", est);
    if (serve_create_job(s, id, &req->scene, scene_json, req->name, req->priority, progress_unix_now(), w, "", extra,
                         err, sizeof err) == NULL) {
        free(w);
        serve_reply_error(s, r, PROTO_E_INTERNAL, "%s", err);
    }
}

void on_status(server *s, const route *r, const proto_msg *req)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_STATUS, true);
    if (req->job[0] != '\0') {
        job *j = jobs_find(&s->jobs, req->job);
        if (j == NULL) {
            serve_reply_error(s, r, PROTO_E_NOT_FOUND, "no job '%s'", req->job);
            return;
        }
        serve_refresh(s, j);
        m.jobs = &j->st;
        m.n_jobs = 1;
        serve_send_reply(s, r, &m);
        return;
    }
    size_t n = s->jobs.n < PROTO_MAX_JOBS ? s->jobs.n : PROTO_MAX_JOBS;
    proto_job_status *all = calloc(n + 1, sizeof *all);
    if (all == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    for (size_t k = 0; k < n; k++) {
        job *j = s->jobs.v[s->jobs.n - 1 - k];
        serve_refresh(s, j);
        all[k] = j->st;
    }
    m.jobs = all;
    m.n_jobs = n;
    m.more = (int64_t)(s->jobs.n - n);
    serve_send_reply(s, r, &m);
    free(all);
}

void on_list(server *s, const route *r, const proto_msg *req)
{
    size_t cap = (size_t)req->limit;
    proto_job_status *sel = calloc(cap + 1, sizeof *sel);
    if (sel == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    size_t n = 0, matched = 0, plen = strlen(req->name_prefix);
    for (size_t k = 0; k < s->jobs.n; k++) {
        job *j = s->jobs.v[s->jobs.n - 1 - k];
        if (req->states != 0 && !(req->states & (1u << j->st.state)))
            continue;
        if (plen > 0 && strncmp(j->st.name, req->name_prefix, plen) != 0)
            continue;
        matched++;
        if (n < cap) {
            serve_refresh(s, j);
            sel[n++] = j->st;
        }
    }
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_LIST, true);
    m.jobs = sel;
    m.n_jobs = n;
    m.more = (int64_t)(matched - n);
    serve_send_reply(s, r, &m);
    free(sel);
}

void on_result(server *s, const route *r, const proto_msg *req)
{
    job *j = jobs_find(&s->jobs, req->job);
    if (j == NULL) {
        serve_reply_error(s, r, PROTO_E_NOT_FOUND, "no job '%s'", req->job);
        return;
    }
    serve_refresh(s, j);
    switch (j->st.state) {
    case PROTO_STATE_QUEUED:
    case PROTO_STATE_RUNNING:
        serve_reply_error(s, r, PROTO_E_NOT_FINISHED, "job '%s' is %s (step %" PRId64 ", %.1f%% of the maximum time)",
                          j->st.job, proto_state_name(j->st.state), j->st.step, 100.0 * j->st.fraction);
        return;
    case PROTO_STATE_FAILED:
        serve_reply_error(s, r, PROTO_E_CONFLICT, "job '%s' failed: %s", j->st.job, j->st.message);
        return;
    case PROTO_STATE_CANCELLED:
        serve_reply_error(s, r, PROTO_E_CONFLICT, "job '%s' was cancelled", j->st.job);
        return;
    case PROTO_STATE_DONE:
    case PROTO_STATE_COUNT:
        break;
    }
    store_task *t = store_task_new(STORE_READ_RESULT, j->dir, j->st.job);
    waiter *w = serve_waiter_new(r, PROTO_OP_RESULT, false);
    if (t == NULL || w == NULL) {
        store_task_free(t);
        free(w);
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    t->want_diagnostics = req->diagnostics;
    t->waiters = w;
    j->tasks++;
    store_push(s->st, t);
    s->store_inflight++;
}

void on_cancel(server *s, const route *r, const proto_msg *req)
{
    job *j = jobs_find(&s->jobs, req->job);
    if (j == NULL) {
        serve_reply_error(s, r, PROTO_E_NOT_FOUND, "no job '%s'", req->job);
        return;
    }
    proto_msg m;
    switch (j->st.state) {
    case PROTO_STATE_CANCELLED:
        proto_msg_init(&m, PROTO_OP_CANCEL, true);
        snprintf(m.job, sizeof m.job, "%s", j->st.job);
        m.state = j->st.state;
        serve_send_reply(s, r, &m);
        return;
    case PROTO_STATE_DONE:
    case PROTO_STATE_FAILED:
        serve_reply_error(s, r, PROTO_E_CONFLICT, "job '%s' has already ended (%s)", j->st.job,
                          proto_state_name(j->st.state));
        return;
    case PROTO_STATE_QUEUED:
    case PROTO_STATE_RUNNING:
    case PROTO_STATE_COUNT:
        break;
    }
    waiter *w = serve_waiter_new(r, PROTO_OP_CANCEL, false);
    if (w == NULL) {
        serve_reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    serve_cancel_job(s, j, w);
}
