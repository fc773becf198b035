/*
 * workers.c -- worker threads that run jobs (workers.h).
 *
 * Each slot is one thread with a mutex and a condition variable.  The loop
 * fills slot->job and signals; the thread runs it (run_job) and goes back to
 * waiting.  Commands arrive as atomic flags, progress leaves as a snapshot
 * under the mutex, the end as one preallocated event (so running out of
 * memory can never lose the report that frees the slot).
 *
 * run_job reads as the life of a job:
 *   build    resume from the newest valid checkpoint, or dust_job_new_loaded
 *            (the particle sets of "file" aggregates read first, "job" ids
 *            resolved in this server's state directory; particles.h)
 *   loop     advance one chunk; publish progress; obey cancel / stop /
 *            checkpoint-now; write periodic checkpoints (every_steps of the
 *            scene, or every_seconds of the scene or the daemon)
 *   hold     DUSTDEM_HOLD (hold.h), as `dustdemd run`: at start (built, no
 *            step taken), at step:N (after the checkpoint due there) and at
 *            end (after result.json); cancel and stop end a hold
 *   end      finished: the final state the disk policy keeps (final.h: a
 *            snapshot or a checkpoint, which a later scene can collide again
 *            as "job": ID), then result.json (atomic), then the checkpoints it
 *            does not keep removed, and WORKER_DONE; or the reason it stopped.
 * The hold points of DUSTDEM_HOLD (hold.h, tests only) are at start, at
 * step N and at the end, as in `dustdemd run`; the loop's cancel and stop
 * end a hold as a stop signal ends the runner's (at the end: still done).
 * wall_seconds in result.json is the job's wall time over every session.
 */
#define _POSIX_C_SOURCE 200809L

#include "workers.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "checkpoint.h"
#include "diagnostics.h"
#include "files.h"
#include "hold.h"
#include "log.h"
#include "particles.h"
#include "progress.h"
#include "result.h"

#define SMALL_SCENE 10000.0 /* particles below which "auto" means one thread */

typedef struct slot {
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    bool started;   /* the thread exists */
    bool has_job;   /* job is set and not yet taken */
    bool busy;      /* between start and the end event */
    bool quit;
    worker_job job;
    event *end_ev;
    atomic_bool cancel, stop, checkpoint_now;
    job_progress progress;
    bool progress_valid;
    events *ev;
    int index;
} slot;

struct workers {
    int n;
    slot *slots;
};

void workers_progress_init(job_progress *p)
{
    memset(p, 0, sizeof *p);
    p->n_particles = PROTO_NONE;
    p->max_steps = PROTO_NONE;
    p->n_largest = PROTO_NONE;
    p->steps_per_s = NAN;
    p->eta_s = NAN;
    p->decidable_step = PROTO_NONE;
    p->decidable_time = NAN;
    p->eta_decidable_s = NAN;
    p->checkpoint_step = PROTO_NONE;
    p->checkpoint_time = NAN;
    p->resumed_step = PROTO_NONE;
}

/* "auto": one thread for small scenes, where OpenMP gains little and loses
 * much on shared CPUs (run.c measured it), else every online CPU. */
static int auto_threads(const dust_scene *sc)
{
    double n = dust_scene_particle_estimate(sc);
    if (n < SMALL_SCENE)
        return 1;
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    return cpus < 1 ? 1 : (cpus > 64 ? 64 : (int)cpus);
}

/* ------------------------------------------------------------ one job */

typedef struct run_ctx {
    slot *s;
    const worker_job *wj;
    int threads;
    double t_session;         /* monotonic start of this session */
    int64_t ckpt_step;        /* newest checkpoint's step, PROTO_NONE none */
    double ckpt_time;         /* its Unix time */
    double ckpt_wall;         /* monotonic time of the last checkpoint (or the start) */
    int64_t ckpt_next_step;   /* next every_steps boundary, 0: none */
    double every_s;           /* cadence in wall seconds, 0 none */
    int64_t every_steps;
    int keep;
    int64_t resumed_step;
    progress_rate rate;
} run_ctx;

static double wall_total(const run_ctx *c)
{
    return c->wj->wall_before + (progress_now() - c->t_session);
}

static void publish(run_ctx *c, const dust_job *job)
{
    dust_progress p;
    dust_job_progress(job, &p);
    job_progress jp;
    workers_progress_init(&jp);
    jp.built = true;
    jp.n_particles = (int64_t)dust_sim_n(dust_job_sim(job));
    jp.step = p.step;
    jp.max_steps = p.max_steps;
    jp.contacts = p.contacts;
    jp.n_largest = (int64_t)p.n_largest;
    jp.time = p.time;
    jp.max_time = p.max_time;
    jp.steps_per_s = c->rate.ema;
    jp.eta_s = progress_eta(&c->rate, &p);
    if (progress_decidable_step(&p) >= 0) {
        jp.decidable_step = progress_decidable_step(&p);
        jp.decidable_time = p.decidable_time;
        jp.eta_decidable_s = progress_eta_decidable(&c->rate, &p);
    }
    jp.checkpoint_step = c->ckpt_step;
    jp.checkpoint_time = c->ckpt_time;
    jp.resumed_step = c->resumed_step;
    jp.wall_seconds = wall_total(c);
    pthread_mutex_lock(&c->s->lock);
    c->s->progress = jp;
    c->s->progress_valid = true;
    pthread_mutex_unlock(&c->s->lock);
}

/* Keeps the newest `keep` checkpoints of the folder. */
static void prune(const run_ctx *c)
{
    ckpt_entry *list = NULL;
    size_t n = 0;
    char err[512];
    if (ckpt_list(c->wj->dir, &list, &n, err, sizeof err) != 0) {
        log_job(LOG_LEVEL_WARNING, c->wj->dir, "job=%s cannot list checkpoints: %s", c->wj->job, err);
        return;
    }
    if (c->keep >= 1 && n > (size_t)c->keep) {
        int removed = 0;
        if (ckpt_prune(c->wj->dir, list[c->keep - 1].step, &removed, err, sizeof err) != 0)
            log_job(LOG_LEVEL_WARNING, c->wj->dir, "job=%s cannot prune checkpoints: %s", c->wj->job, err);
    }
    free(list);
}

/* Writes a checkpoint of the job as it stands (unless one of this step
 * exists); reports it to the loop.  A failure is logged, the run goes on. */
static void checkpoint(run_ctx *c, const dust_job *job, const char *why)
{
    dust_progress p;
    dust_job_progress(job, &p);
    c->ckpt_wall = progress_now();
    if (c->ckpt_step == p.step)
        return;
    dust_job_state js;
    char err[1024], path[STORE_PATH_MAX + 64];
    dust_status ds = dust_job_export(job, &js);
    if (ds != DUST_OK) {
        log_job(LOG_LEVEL_ERROR, c->wj->dir, "job=%s checkpoint at step %" PRId64 " failed: export: %s",
                c->wj->job, p.step, dust_strerror(ds));
        return;
    }
    ckpt_meta meta;
    memset(&meta, 0, sizeof meta);
    meta.run = c->wj->run;
    meta.wall_seconds = wall_total(c);
    meta.threads = c->threads;
    ckpt_stats stats;
    memset(&stats, 0, sizeof stats);
    ckpt_status cs = ckpt_write(c->wj->dir, &js, &meta, path, sizeof path, &stats, err, sizeof err);
    dust_job_state_free(&js);
    if (cs != CKPT_OK) {
        log_job(LOG_LEVEL_ERROR, c->wj->dir, "job=%s checkpoint at step %" PRId64 " failed: %s", c->wj->job, p.step,
                err);
        return;
    }
    c->ckpt_step = p.step;
    c->ckpt_time = progress_unix_now();
    log_job(LOG_LEVEL_INFO, c->wj->dir, "job=%s checkpoint step=%" PRId64 " (%s) %.1f MB in %.3f s", c->wj->job,
            p.step, why, (double)stats.bytes / 1e6, stats.seconds);
    prune(c);
    publish(c, job);
    event *ev = events_alloc(EV_CHECKPOINT);
    if (ev != NULL) {
        ev->slot = c->s->index;
        snprintf(ev->job, sizeof ev->job, "%s", c->wj->job);
        ev->progress = c->s->progress;
        events_push(c->s->ev, ev);
    }
}

/* The server's state directory: two levels above the job's folder
 * (<state>/jobs/<id>); "job" aggregates are resolved there. */
static void job_state_dir(const worker_job *wj, char *buf, size_t cap)
{
    snprintf(buf, cap, "%s", wj->dir);
    for (int up = 0; up < 2; up++) {
        char *slash = strrchr(buf, '/');
        if (slash != NULL)
            *slash = '\0';
    }
}

/* The newest checkpoint that passes every check, imported; NULL if none.
 * Files that fail are set aside with the reason logged. */
static dust_job *resume(run_ctx *c)
{
    const worker_job *wj = c->wj;
    char err[1024];
    ckpt_entry *list = NULL;
    size_t n = 0;
    if (ckpt_list(wj->dir, &list, &n, err, sizeof err) != 0) {
        log_job(LOG_LEVEL_WARNING, wj->dir, "job=%s cannot list checkpoints: %s", wj->job, err);
        return NULL;
    }
    /* The resolved scene of this job, to recognise its own checkpoints (a
     * "file" target needs its particle set for that: read it again). */
    dust_scene want = wj->scene;
    char state_dir[STORE_PATH_MAX];
    job_state_dir(wj, state_dir, sizeof state_dir);
    dust_particle_set sets[2];
    const dust_particle_set *loaded[2] = {NULL, NULL};
    if (particles_load_scene(&want, NULL, state_dir, sets, loaded, err, sizeof err) != 0) {
        /* its checkpoints cannot be recognised now: leave them untouched */
        log_job(LOG_LEVEL_WARNING, wj->dir, "job=%s cannot read its aggregate files again: %s", wj->job, err);
        free(list);
        return NULL;
    }
    dust_status rs = dust_scene_resolve_loaded(&want, loaded, err, sizeof err);
    particles_free_scene(sets);
    dust_job *job = NULL;
    for (size_t i = 0; i < n && job == NULL; i++) {
        char path[STORE_PATH_MAX + CKPT_NAME_MAX + 2];
        snprintf(path, sizeof path, "%s/%s", wj->dir, list[i].name);
        dust_job_state js;
        ckpt_meta meta;
        ckpt_status cs = ckpt_read(path, &js, &meta, NULL, err, sizeof err);
        if (cs == CKPT_OK) {
            bool same = false;
            if (rs == DUST_OK && proto_scene_same_run(&want, &js.scene, &same) != DUST_OK)
                same = false;
            if (!same) {
                snprintf(err, sizeof err, "it holds another scene than this job's");
                cs = CKPT_EBAD;
            } else {
                dust_status ds = dust_job_import(&job, &js, c->threads, err, sizeof err);
                if (ds != DUST_OK) {
                    job = NULL;
                    cs = CKPT_EBAD;
                }
            }
            dust_job_state_free(&js);
        }
        if (job != NULL) {
            struct stat stt;
            c->ckpt_step = list[i].step;
            c->ckpt_time = stat(path, &stt) == 0 ? (double)stt.st_mtime : NAN; /* when it was written */
            c->resumed_step = list[i].step;
            log_job(LOG_LEVEL_NOTICE, wj->dir, "job=%s resumed from %s (step %" PRId64 ")", wj->job, list[i].name,
                    list[i].step);
            break;
        }
        log_job(LOG_LEVEL_WARNING, wj->dir, "job=%s checkpoint %s skipped: %s", wj->job, list[i].name, err);
        if (cs == CKPT_EBAD || cs == CKPT_EREFUSED) {
            char aside[CKPT_NAME_MAX + 32], err2[512];
            if (ckpt_set_aside(wj->dir, list[i].name, aside, sizeof aside, err2, sizeof err2) == 0)
                log_job(LOG_LEVEL_WARNING, wj->dir, "job=%s set %s aside as %s", wj->job, list[i].name, aside);
        }
    }
    free(list);
    return job;
}

/* The final state the disk policy keeps, before result.json (final.h).  A
 * failure is logged and the run still ends with its result: the
 * checkpoints then stay (final_prune keeps them without a snapshot). */
static void keep_final_state(run_ctx *c, const dust_job *job)
{
    final_policy p = c->wj->keep_finished;
    if (final_wants_checkpoint(p))
        checkpoint(c, job, "end");
    if (final_wants_snapshot(p)) {
        char err[1024];
        uint64_t bytes = 0;
        if (final_snapshot(c->wj->dir, dust_job_sim(job), &bytes, err, sizeof err) != 0)
            log_job(LOG_LEVEL_ERROR, c->wj->dir, "job=%s final snapshot failed: %s", c->wj->job, err);
        else
            log_job(LOG_LEVEL_INFO, c->wj->dir, "job=%s final snapshot %.1f MB (snapshots.xmf)", c->wj->job,
                    (double)bytes / 1e6);
    }
}

/* A row of DIR/diagnostics.csv; a failed write is logged and ends the file. */
static void worker_diag(run_ctx *c, diag_file **diag, const dust_job *job)
{
    char err[1024];
    if (*diag != NULL && diag_sample(*diag, job, err, sizeof err) != 0) {
        log_job(LOG_LEVEL_ERROR, c->wj->dir, "job=%s no more diagnostics rows: %s", c->wj->job, err);
        diag_close(diag);
    }
}

/* After result.json: the checkpoints the policy does not keep. */
static void drop_checkpoints(const run_ctx *c)
{
    char err[1024];
    int removed = 0;
    if (final_prune(c->wj->dir, c->wj->keep_finished, &removed, err, sizeof err) != 0)
        log_job(LOG_LEVEL_WARNING, c->wj->dir, "job=%s removing its checkpoints: %s", c->wj->job, err);
    else if (removed > 0)
        log_job(LOG_LEVEL_INFO, c->wj->dir, "job=%s finished: %d checkpoint%s removed (keep-finished %s)", c->wj->job,
                removed, removed == 1 ? "" : "s", final_policy_name(c->wj->keep_finished));
}

/* Writes result.json; false with err on failure. */
static bool write_result(run_ctx *c, const dust_job *job, char *msg, size_t msglen)
{
    dust_result res;
    memset(&res, 0, sizeof res);
    char err[1024];
    dust_status ds = dust_job_result(job, &res, err, sizeof err);
    if (ds != DUST_OK) {
        snprintf(msg, msglen, "cannot compute the result (%s): %.400s", dust_strerror(ds), err);
        return false;
    }
    char *text = proto_result_to_json(&res, dust_job_scene(job), wall_total(c));
    bool ok = false;
    if (text == NULL)
        snprintf(msg, msglen, "out of memory encoding the result");
    else if (files_write_atomic(c->wj->dir, "result.json", text, strlen(text), err, sizeof err) != 0)
        snprintf(msg, msglen, "cannot write result.json: %.400s", err);
    else {
        ok = true;
        snprintf(msg, msglen, "%s: N_lar %zu of %zu, f_gro %.6g, %" PRId64 " steps", dust_outcome_name(res.outcome),
                 res.n_largest, res.n_total, res.f_gro, res.steps);
    }
    free(text);
    dust_result_free(&res);
    return ok;
}

/* A hold of DUSTDEM_HOLD ends early on cancel or stop (hold.h). */
static int hold_stopped(void *arg)
{
    slot *s = arg;
    return atomic_load(&s->cancel) || atomic_load(&s->stop);
}

/* Holds job wj at point kind (step) when DUSTDEM_HOLD asks for it; false
 * with msg when the hold file cannot be written. */
static bool hold_point(slot *s, const worker_job *wj, hold_kind kind, int64_t step, char *msg, size_t msglen)
{
    if (!hold_wanted(wj->dir, kind, step))
        return true;
    char err[512];
    log_job(LOG_LEVEL_INFO, wj->dir, "job=%s held at %s%" PRId64 " (DUSTDEM_HOLD)", wj->job,
            kind == HOLD_STEP ? "step " : (kind == HOLD_START ? "start, step " : "end, step "), step);
    if (hold_wait_until(wj->dir, kind, step, hold_stopped, s, err, sizeof err) < 0) {
        snprintf(msg, msglen, "DUSTDEM_HOLD: %.400s", err);
        return false;
    }
    return true;
}

static worker_end run_job(slot *s, const worker_job *wj, char *msg, size_t msglen, job_progress *final)
{
    run_ctx c;
    memset(&c, 0, sizeof c);
    c.s = s;
    c.wj = wj;
    c.threads = wj->threads > 0 ? wj->threads : auto_threads(&wj->scene);
    c.t_session = progress_now();
    c.ckpt_step = PROTO_NONE;
    c.ckpt_time = NAN;
    c.resumed_step = PROTO_NONE;
    c.keep = wj->run.checkpoint_keep > 0 ? (int)wj->run.checkpoint_keep : wj->checkpoint_keep;
    bool scene_cadence = wj->run.checkpoint_every_steps > 0 || !isnan(wj->run.checkpoint_every_seconds);
    c.every_steps = (int64_t)wj->run.checkpoint_every_steps;
    c.every_s = scene_cadence ? (isnan(wj->run.checkpoint_every_seconds) ? 0 : wj->run.checkpoint_every_seconds)
                              : wj->checkpoint_every_s;

    char err[1024];
    if (hold_check(err, sizeof err) != 0) {
        snprintf(msg, msglen, "%.400s", err);
        return WORKER_FAILED;
    }
    dust_job *job = wj->resume ? resume(&c) : NULL;
    bool resumed_from_scene = false;
    if (job == NULL) {
        char state_dir[STORE_PATH_MAX];
        job_state_dir(wj, state_dir, sizeof state_dir);
        dust_particle_set sets[2];
        const dust_particle_set *loaded[2];
        if (particles_load_scene(&wj->scene, NULL, state_dir, sets, loaded, err, sizeof err) != 0) {
            snprintf(msg, msglen, "the scene was refused: %.400s", err);
            return WORKER_FAILED;
        }
        dust_status ds = dust_job_new_loaded(&job, &wj->scene, loaded, c.threads, err, sizeof err);
        particles_free_scene(sets);
        if (ds != DUST_OK) {
            snprintf(msg, msglen, "the scene was refused (%s): %.400s", dust_strerror(ds), err);
            return WORKER_FAILED;
        }
        if (wj->resume)
            c.resumed_step = 0;
        resumed_from_scene = true;
        log_job(LOG_LEVEL_INFO, wj->dir, "job=%s started%s: N = %zu, %d thread%s", wj->job,
                wj->resume ? " from its scene" : "", dust_sim_n(dust_job_sim(job)), c.threads,
                c.threads == 1 ? "" : "s");
    }
    /* a "job" remnant's N is known only once built: checked before any step */
    if (particles_check_limit(dust_sim_n(dust_job_sim(job)), wj->max_particles, err, sizeof err) != 0) {
        snprintf(msg, msglen, "the scene was refused: %.400s", err);
        dust_job_destroy(&job);
        return WORKER_FAILED;
    }
    dust_progress p;
    dust_job_progress(job, &p);
    /* DIR/diagnostics.csv (diagnostics.h): resumed from a checkpoint, the
     * rows up to its step are kept; a failure costs the file, not the job */
    diag_file *diag = NULL;
    const int64_t diag_every = diag_every_steps(&wj->run, dust_job_scene(job), dust_sim_dt(dust_job_sim(job)));
    if (diag_every > 0) {
        if (diag_open(&diag, wj->dir, resumed_from_scene ? -1 : p.step, err, sizeof err) != 0)
            log_job(LOG_LEVEL_ERROR, wj->dir, "job=%s no diagnostics: %s", wj->job, err);
        else if (p.step % diag_every == 0)
            worker_diag(&c, &diag, job);
    }
    progress_rate_init(&c.rate, progress_now(), p.step);
    c.ckpt_wall = progress_now();
    if (c.every_steps > 0)
        c.ckpt_next_step = (p.step / c.every_steps + 1) * c.every_steps;
    if (!p.finished && hold_wanted(wj->dir, HOLD_START, p.step))
        checkpoint(&c, job, "start"); /* as `dustdemd run`: step 0 is checkpointed when held there */
    publish(&c, job);

    worker_end end = WORKER_DONE;
    int64_t chunk = 16;
    bool finished = p.finished;
    if (!finished && !hold_point(s, wj, HOLD_START, p.step, msg, msglen)) {
        end = WORKER_FAILED;
        finished = true;
    }
    while (!finished) {
        if (atomic_load(&s->cancel)) {
            end = WORKER_CANCELLED;
            snprintf(msg, msglen, "cancelled at step %" PRId64, p.step);
            break;
        }
        if (atomic_load(&s->stop)) {
            checkpoint(&c, job, "shutdown");
            end = WORKER_STOPPED;
            snprintf(msg, msglen, "interrupted by a daemon shutdown at step %" PRId64 "%s", p.step,
                     c.ckpt_step == p.step ? " (checkpointed)" : "");
            break;
        }
        if (atomic_exchange(&s->checkpoint_now, false))
            checkpoint(&c, job, "requested");

        int64_t n = chunk;
        if (c.ckpt_next_step > 0 && c.ckpt_next_step - p.step < n)
            n = c.ckpt_next_step - p.step;
        if (diag != NULL && diag_every - p.step % diag_every < n)
            n = diag_every - p.step % diag_every;
        int64_t hold_at = hold_next_step(wj->dir, p.step);
        if (hold_at > 0 && hold_at - p.step < n)
            n = hold_at - p.step;
        double t0 = progress_now();
        dust_status ds = dust_job_advance(job, n, &finished, err, sizeof err);
        double t1 = progress_now();
        dust_job_progress(job, &p);
        if (ds != DUST_OK) {
            snprintf(msg, msglen, "the simulation failed at step %" PRId64 " (%s): %.400s", p.step,
                     dust_strerror(ds), err);
            end = WORKER_FAILED;
            break;
        }
        progress_rate_sample(&c.rate, t1, p.step);
        publish(&c, job);

        /* Aim the next chunk at WORKERS_CHUNK_S, changing by at most 4x. */
        double took = t1 - t0, scale = took > 0 ? WORKERS_CHUNK_S / took : 4.0;
        scale = scale > 4.0 ? 4.0 : (scale < 0.25 ? 0.25 : scale);
        double next = (double)chunk * scale;
        chunk = next < 1.0 ? 1 : (next > 1e9 ? 1000000000 : (int64_t)next);

        if (finished)
            break;
        if (diag != NULL && p.step % diag_every == 0)
            worker_diag(&c, &diag, job); /* before this step's checkpoint, as `dustdemd run` */
        if (c.ckpt_next_step > 0 && p.step >= c.ckpt_next_step) {
            checkpoint(&c, job, "every_steps");
            c.ckpt_next_step = (p.step / c.every_steps + 1) * c.every_steps;
        } else if (c.every_s > 0 && t1 - c.ckpt_wall >= c.every_s) {
            checkpoint(&c, job, "every_seconds");
        }
        if (hold_at == p.step && !hold_point(s, wj, HOLD_STEP, p.step, msg, msglen)) {
            end = WORKER_FAILED;
            break;
        }
    }

    if (end == WORKER_DONE) {
        worker_diag(&c, &diag, job); /* the last row: the state result.json reports */
        keep_final_state(&c, job);
        if (write_result(&c, job, msg, msglen)) {
            log_job(LOG_LEVEL_INFO, wj->dir, "job=%s done: %s (%.3f s wall)", wj->job, msg, wall_total(&c));
            drop_checkpoints(&c);
            char hmsg[512];
            if (!hold_point(s, wj, HOLD_END, p.step, hmsg, sizeof hmsg))
                log_job(LOG_LEVEL_ERROR, wj->dir, "job=%s %s", wj->job, hmsg);
        } else {
            end = WORKER_FAILED;
        }
    }
    publish(&c, job);
    pthread_mutex_lock(&s->lock);
    *final = s->progress;
    pthread_mutex_unlock(&s->lock);
    diag_close(&diag);
    dust_job_destroy(&job);
    return end;
}

/* ------------------------------------------------------------ threads */

static void *worker_thread(void *arg)
{
    slot *s = arg;
    for (;;) {
        pthread_mutex_lock(&s->lock);
        while (!s->has_job && !s->quit)
            pthread_cond_wait(&s->cond, &s->lock);
        if (!s->has_job) {
            pthread_mutex_unlock(&s->lock);
            break;
        }
        s->has_job = false;
        worker_job wj = s->job;
        event *ev = s->end_ev;
        s->end_ev = NULL;
        pthread_mutex_unlock(&s->lock);

        job_progress final;
        workers_progress_init(&final);
        /* one writer per job folder, as `dustdemd run` (e.g. a Slurm job of
         * it, from a daemon that ran with --executor slurm, still runs) */
        int lock_fd = -1;
        int locked = files_lock_dir(wj.dir, &lock_fd, ev->message, sizeof ev->message);
        if (locked != 0) {
            ev->end = WORKER_FAILED;
            if (locked == 1)
                strncat(ev->message, ": is a copy of this job still running elsewhere?",
                        sizeof ev->message - strlen(ev->message) - 1);
        } else {
            ev->end = run_job(s, &wj, ev->message, sizeof ev->message, &final);
            close(lock_fd);
        }
        if (ev->end == WORKER_FAILED)
            log_job(LOG_LEVEL_ERROR, wj.dir, "job=%s failed: %s", wj.job, ev->message);
        ev->progress = final;
        ev->slot = s->index;
        snprintf(ev->job, sizeof ev->job, "%s", wj.job);

        pthread_mutex_lock(&s->lock);
        s->busy = false;
        s->progress_valid = false;
        pthread_mutex_unlock(&s->lock);
        events_push(s->ev, ev);
    }
    return NULL;
}

workers *workers_new(int n, events *ev, char *err, size_t errlen)
{
    workers *w = calloc(1, sizeof *w);
    if (w == NULL || (w->slots = calloc((size_t)n, sizeof *w->slots)) == NULL) {
        free(w);
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    w->n = n;
    for (int i = 0; i < n; i++) {
        slot *s = &w->slots[i];
        s->index = i;
        s->ev = ev;
        pthread_mutex_init(&s->lock, NULL);
        pthread_cond_init(&s->cond, NULL);
        atomic_init(&s->cancel, false);
        atomic_init(&s->stop, false);
        atomic_init(&s->checkpoint_now, false);
        int rc = pthread_create(&s->thread, NULL, worker_thread, s);
        if (rc != 0) {
            snprintf(err, errlen, "cannot start worker %d: %s", i, strerror(rc));
            w->n = i + 1;
            workers_destroy(&w);
            return NULL;
        }
        s->started = true;
    }
    return w;
}

void workers_destroy(workers **wp)
{
    if (wp == NULL || *wp == NULL)
        return;
    workers *w = *wp;
    for (int i = 0; i < w->n; i++) {
        slot *s = &w->slots[i];
        pthread_mutex_lock(&s->lock);
        s->quit = true;
        pthread_cond_signal(&s->cond);
        pthread_mutex_unlock(&s->lock);
    }
    for (int i = 0; i < w->n; i++) {
        slot *s = &w->slots[i];
        if (s->started)
            pthread_join(s->thread, NULL);
        events_free(s->end_ev);
        pthread_cond_destroy(&s->cond);
        pthread_mutex_destroy(&s->lock);
    }
    free(w->slots);
    free(w);
    *wp = NULL;
}

int workers_count(const workers *w)
{
    return w->n;
}

int workers_start(workers *w, int i, const worker_job *j, char *err, size_t errlen)
{
    if (i < 0 || i >= w->n) {
        snprintf(err, errlen, "no worker %d", i);
        return -1;
    }
    slot *s = &w->slots[i];
    event *ev = events_alloc(EV_WORKER_END);
    if (ev == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    pthread_mutex_lock(&s->lock);
    if (s->busy) {
        pthread_mutex_unlock(&s->lock);
        events_free(ev);
        snprintf(err, errlen, "worker %d is busy", i);
        return -1;
    }
    s->job = *j;
    s->end_ev = ev;
    s->has_job = true;
    s->busy = true;
    s->progress_valid = false;
    atomic_store(&s->cancel, false);
    atomic_store(&s->stop, false);
    atomic_store(&s->checkpoint_now, false);
    pthread_cond_signal(&s->cond);
    pthread_mutex_unlock(&s->lock);
    return 0;
}

void workers_cancel(workers *w, int i)
{
    if (i >= 0 && i < w->n)
        atomic_store(&w->slots[i].cancel, true);
}

void workers_stop(workers *w, int i)
{
    if (i >= 0 && i < w->n)
        atomic_store(&w->slots[i].stop, true);
}

void workers_checkpoint(workers *w, int i)
{
    if (i >= 0 && i < w->n)
        atomic_store(&w->slots[i].checkpoint_now, true);
}

bool workers_progress(workers *w, int i, job_progress *out)
{
    if (i < 0 || i >= w->n)
        return false;
    slot *s = &w->slots[i];
    pthread_mutex_lock(&s->lock);
    bool ok = s->busy && s->progress_valid;
    if (ok)
        *out = s->progress;
    pthread_mutex_unlock(&s->lock);
    return ok;
}
