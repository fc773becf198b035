/*
 * slurm_job.c -- the Slurm executor's work on one slot's job: the time
 * limit asked for, submitting (sbatch), adopting what Slurm already runs,
 * following its progress, cancelling what is ours (confirmed by scontrol)
 * and judging its end (done, failed, or submitted again).  The thread that
 * calls it, and the design: executor_slurm.c; the shared state:
 * slurm_exec.h.
 */
#define _GNU_SOURCE

#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "checkpoint.h"
#include "exit_status.h"
#include "jobs.h"
#include "log.h"
#include "proc.h"
#include "progress.h"
#include "progress_file.h"
#include "slurm_exec.h"

/* ------------------------------------------------------------- time limit */

/* The time limit of one Slurm job of work particle-steps, minutes (see
 * slurm_exec.h). */
int slurm_time_limit(const executor_config *cfg, double work, double measured_rate, size_t measured_on, char *why,
                     size_t cap)
{
    if (strcmp(cfg->time, "auto") != 0) {
        snprintf(why, cap, "--slurm-time %s", cfg->time);
        return atoi(cfg->time);
    }
    double rate;
    if (measured_on >= SLURM_CALIBRATE_MIN && isfinite(measured_rate) && measured_rate > 0) {
        rate = measured_rate;
        snprintf(why, cap, "auto: %.3g particle-steps/s measured on %zu finished jobs", rate, measured_on);
    } else {
        rate = cfg->rate * (double)cfg->cpus;
        snprintf(why, cap, "auto: the fixed --slurm-rate %.3g x %d CPU%s until %d jobs have finished (%zu so far)",
                 cfg->rate, cfg->cpus, cfg->cpus == 1 ? "" : "s", SLURM_CALIBRATE_MIN, measured_on);
    }
    if (!(work >= 0))
        return cfg->time_max;
    double minutes = ceil((1.5 * work / rate + 2.0 * cfg->signal_margin + 300.0) / 60.0);
    if (!(minutes < (double)cfg->time_max))
        return cfg->time_max;
    return minutes < SLURM_MIN_LIMIT_MIN ? SLURM_MIN_LIMIT_MIN : (int)minutes;
}

/* The time limit of one Slurm job of this slot's scene: its work is its
 * particles x the steps to its max_time (a scene that does not resolve
 * gets --slurm-time-max). */
static int time_limit(const slurm_exec *x, const sslot *s, char *why, size_t cap)
{
    dust_scene r = s->w.scene;
    char err[256];
    double work = -1;
    if (dust_scene_resolve(&r, err, sizeof err) == DUST_OK) {
        double dt = r.time_step * dust_time_unit(&r.material);
        double steps = dt > 0 ? r.stop.max_time / dt : 1e12;
        work = jobs_estimate_particles(&s->w.scene) * steps;
    }
    return slurm_time_limit(&x->cfg, work, s->w.measured_rate, s->w.measured_on, why, cap);
}

/* USR1 this many seconds before the limit: the margin, at most half the
 * window. */
static int signal_margin(const slurm_exec *x, int limit_min)
{
    double m = x->cfg.signal_margin, half = 30.0 * limit_min;
    return (int)(m < half ? m : half);
}

/* ---------------------------------------------------------------- helpers */

void slurm_exec_token(const slurm_exec *x, const char *job_id, char *tok, size_t cap)
{
    snprintf(tok, cap, "dustdem:%s:%s", x->instance, job_id);
}

static bool file_exists(const char *dir, const char *name)
{
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

/* Step of the newest checkpoint in dir, or -1. */
static int64_t newest_checkpoint(const char *dir)
{
    ckpt_entry *list = NULL;
    size_t n = 0;
    char err[256];
    int64_t step = -1;
    if (ckpt_list(dir, &list, &n, err, sizeof err) == 0 && n > 0)
        step = list[0].step;
    free(list);
    return step;
}

static void publish(slurm_exec *x, sslot *s)
{
    pthread_mutex_lock(&x->lock);
    s->progress = s->tp;
    s->progress_valid = true;
    pthread_mutex_unlock(&x->lock);
}

/* Ends the slot's job: exactly one EV_WORKER_END.  A cancelled job is also
 * forgotten (forget_round): whatever Slurm job of it a listing missed is
 * cancelled when one shows it. */
void slurm_exec_end_slot(slurm_exec *x, int i, worker_end end, const char *fmt, ...)
{
    sslot *s = &x->slots[i];
    pthread_mutex_lock(&x->lock);
    event *ev = s->end_ev;
    s->end_ev = NULL;
    s->busy = false;
    s->progress_valid = false;
    s->phase = SP_IDLE;
    pthread_mutex_unlock(&x->lock);
    if (ev == NULL)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(ev->message, sizeof ev->message, fmt, ap);
    va_end(ap);
    ev->end = end;
    ev->slot = i;
    ev->progress = s->tp;
    ev->progress.note[0] = '\0';
    ev->progress.steps_per_s = NAN;
    ev->progress.eta_s = NAN;
    ev->progress.eta_decidable_s = NAN;
    snprintf(ev->job, sizeof ev->job, "%s", s->w.job);
    if (end == WORKER_FAILED)
        log_job(LOG_LEVEL_ERROR, s->w.dir, "job=%s failed: %s", s->w.job, ev->message);
    else
        log_job(LOG_LEVEL_INFO, s->w.dir, "job=%s %s: %s", s->w.job,
                end == WORKER_DONE ? "done" : end == WORKER_CANCELLED ? "cancelled" : "left", ev->message);
    events_push(x->ev, ev);
    if (end == WORKER_CANCELLED)
        slurm_exec_forget_add(x, NULL, s->w.job, s->w.dir, false);
}

/* The run's progress.json (any attempt's numbers; its rate only while
 * this Slurm job runs it) and Slurm's word, into the slot's progress. */
void slurm_exec_update_progress(slurm_exec *x, int i, const slurm_job_entry *e)
{
    sslot *s = &x->slots[i];
    progress_record pr;
    char err[512];
    job_progress *p = &s->tp;
    if (progress_file_read(s->w.dir, &pr, err, sizeof err) == 0 && pr.n_particles >= 0) {
        bool current = strcmp(pr.slurm_job_id, s->slurm_id) == 0;
        bool running = current && pr.state == PROGRESS_RUNNING && e != NULL && strcmp(e->state, "RUNNING") == 0;
        p->built = true;
        p->n_particles = pr.n_particles;
        p->step = pr.step;
        p->max_steps = pr.max_steps;
        p->contacts = pr.contacts;
        p->n_largest = pr.n_largest;
        p->time = isnan(pr.time) ? 0.0 : pr.time;
        p->max_time = isnan(pr.max_time) ? 0.0 : pr.max_time;
        p->steps_per_s = running ? pr.steps_per_s : NAN;
        p->eta_s = running ? pr.eta_s : NAN;
        p->decidable_step = pr.decidable_step >= 0 ? pr.decidable_step : PROTO_NONE;
        p->decidable_time = pr.decidable_step >= 0 ? pr.decidable_time : NAN;
        p->eta_decidable_s = running ? pr.eta_decidable_s : NAN;
        if (pr.checkpoint_step >= 0) {
            p->checkpoint_step = pr.checkpoint_step;
            p->checkpoint_time = pr.checkpoint_time;
        }
        p->resumed_step = pr.resumed_step;
        p->wall_seconds = pr.wall_seconds;
    }
    if (e != NULL) {
        bool pending = strcmp(e->state, "PENDING") == 0;
        snprintf(p->note, sizeof p->note, "Slurm job %s %s%s%.24s%s%.48s%s", s->slurm_id, e->state,
                 !pending && strcmp(e->host, "n/a") != 0 && e->host[0] ? " on " : "",
                 !pending && strcmp(e->host, "n/a") != 0 ? e->host : "", pending && e->reason[0] ? " (" : "",
                 pending ? e->reason : "", pending && e->reason[0] ? ")" : "");
    }
    publish(x, s);
    if (p->checkpoint_step != PROTO_NONE && p->checkpoint_step > s->reported_ckpt) {
        s->reported_ckpt = p->checkpoint_step;
        event *ev = events_alloc(EV_CHECKPOINT);
        if (ev != NULL) {
            ev->slot = i;
            snprintf(ev->job, sizeof ev->job, "%s", s->w.job);
            ev->progress = *p;
            events_push(x->ev, ev);
        }
    }
}

void slurm_exec_scancel(const sslot *s, const char *id, const char *why)
{
    char err[PROC_ERR_MAX + 64];
    if (slurm_cancel(id, err, sizeof err) != 0)
        log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s scancel %s (%s) failed: %s", s->w.job, id, why, err);
    else
        log_job(LOG_LEVEL_INFO, s->w.dir, "job=%s scancel %s: %s", s->w.job, id, why);
}

/* What scontrol says of Slurm job id, asked before anything is concluded
 * from its absence in a listing (squeue may print a blank or partial one)
 * and before a job missing from it is cancelled.  An id Slurm has given to
 * a job without this token (ids are reused) is GONE, d cleared. */
confirm slurm_exec_confirm(slurm_exec *x, const char *id, const char *token, slurm_job_detail *d)
{
    char err[PROC_ERR_MAX + 64];
    int rc = slurm_show(id, d, err, sizeof err);
    if (rc < 0) {
        if (progress_now() - x->last_show_warning >= SLURM_WARN_EVERY_S) {
            x->last_show_warning = progress_now();
            log_msg(LOG_LEVEL_WARNING, "cannot ask Slurm about job %s (nothing is decided until it works): %s", id,
                    err);
        }
        return CONFIRM_UNKNOWN;
    }
    if (rc == 0 && strcmp(d->id, id) == 0 && strcmp(d->comment, token) == 0 &&
        (d->uid[0] == '\0' || strcmp(d->uid, x->uid) == 0))
        return slurm_state_terminal(d->state) ? CONFIRM_ENDED : CONFIRM_LIVE;
    memset(d, 0, sizeof *d);
    d->restarts = -1;
    return CONFIRM_GONE;
}

/* A listing entry made of what scontrol said, for slurm_exec_update_progress. */
static void entry_of(const slurm_job_detail *d, slurm_job_entry *e)
{
    memset(e, 0, sizeof *e);
    snprintf(e->id, sizeof e->id, "%s", d->id);
    snprintf(e->state, sizeof e->state, "%s", d->state);
    snprintf(e->host, sizeof e->host, "%s", d->host[0] && strcmp(d->host, "(null)") != 0 ? d->host : "n/a");
    snprintf(e->comment, sizeof e->comment, "%s", d->comment);
    snprintf(e->reason, sizeof e->reason, "%s", d->reason);
}

/* Any other live Slurm job in L carrying this job's token is cancelled
 * (once each).  The one kept is the one the server follows, slurm_id,
 * which slurm.json names: a restarted server adopts that one too, nothing
 * is rewritten, and cancelling the other is safe even while it runs -- on
 * scancel's SIGTERM its run checkpoints and exits and its script does not
 * requeue it; the folder lock kept the two from ever writing at once, and
 * the kept one resumes from the newest checkpoint (a copy that waited for
 * the folder in vain requeues itself). */
void slurm_exec_cancel_duplicates(sslot *s, const slurm_listing *L)
{
    for (size_t k = 0; k < L->n; k++) {
        const slurm_job_entry *o = &L->v[k];
        if (strcmp(o->comment, s->rec.token) != 0 || strcmp(o->id, s->slurm_id) == 0 || slurm_state_terminal(o->state))
            continue;
        bool sent = false;
        for (int d = 0; d < s->n_dup && d < SLURM_DUP_MEMORY && !sent; d++)
            sent = strcmp(s->dup_sent[d], o->id) == 0;
        if (sent)
            continue;
        char why[SLURM_ID_MAX + 96];
        snprintf(why, sizeof why, "a second live Slurm job of this job (%s); Slurm job %s is kept", o->state,
                 s->slurm_id);
        slurm_exec_scancel(s, o->id, why);
        snprintf(s->dup_sent[s->n_dup % SLURM_DUP_MEMORY], SLURM_ID_MAX, "%s", o->id);
        s->n_dup++;
    }
}

/* The first live Slurm job in L with this job's token other than slurm_id. */
static const slurm_job_entry *other_live(const sslot *s, const slurm_listing *L)
{
    for (size_t k = 0; k < L->n; k++)
        if (strcmp(L->v[k].comment, s->rec.token) == 0 && strcmp(L->v[k].id, s->slurm_id) != 0 &&
            !slurm_state_terminal(L->v[k].state))
            return &L->v[k];
    return NULL;
}

static int save_record(sslot *s)
{
    char err[1024];
    if (slurm_record_write(s->w.dir, &s->rec, err, sizeof err) != 0) {
        log_job(LOG_LEVEL_ERROR, s->w.dir, "job=%s cannot record its Slurm job: %s", s->w.job, err);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------ submitting */

void slurm_exec_submit(slurm_exec *x, int i)
{
    sslot *s = &x->slots[i];
    char why[160];
    int limit = time_limit(x, s, why, sizeof why);
    int margin = signal_margin(x, limit);
    char name[PROTO_JOB_ID_MAX + 32], comment[SLURM_TOKEN_MAX + 16], chdir[PATH_MAX + 16], output[PATH_MAX + 32];
    char signal[48], time[32], cpus[32], partition[160], account[160], extra[sizeof x->cfg.sbatch_args];
    const char *argv[SLURM_MAX_ARGS * 2];
    int n = 0;
    snprintf(name, sizeof name, "--job-name=dustdem-%s", s->w.job);
    slurm_exec_token(x, s->w.job, s->rec.token, sizeof s->rec.token);
    snprintf(comment, sizeof comment, "--comment=%s", s->rec.token);
    snprintf(chdir, sizeof chdir, "--chdir=%s", s->w.dir);
    snprintf(output, sizeof output, "--output=%s/slurm.out", s->w.dir);
    snprintf(signal, sizeof signal, "--signal=B:USR1@%d", margin);
    snprintf(time, sizeof time, "--time=%d", limit);
    snprintf(cpus, sizeof cpus, "--cpus-per-task=%d", x->cfg.cpus);
    argv[n++] = "sbatch";
    argv[n++] = "--parsable";
    argv[n++] = name;
    argv[n++] = comment;
    argv[n++] = chdir;
    argv[n++] = output;
    argv[n++] = "--open-mode=append";
    argv[n++] = "--requeue";
    argv[n++] = signal;
    argv[n++] = time;
    argv[n++] = "--nodes=1";
    argv[n++] = "--ntasks=1";
    argv[n++] = cpus;
    if (x->cfg.partition[0]) {
        snprintf(partition, sizeof partition, "--partition=%s", x->cfg.partition);
        argv[n++] = partition;
    }
    if (x->cfg.account[0]) {
        snprintf(account, sizeof account, "--account=%s", x->cfg.account);
        argv[n++] = account;
    }
    memcpy(extra, x->cfg.sbatch_args, sizeof extra);
    int nx = 0;
    char err[PROC_ERR_MAX + 256];
    if (slurm_sbatch_args_split(extra, argv + n, SLURM_MAX_ARGS, &nx, err, sizeof err) != 0) { /* checked at start */
        slurm_exec_end_slot(x, i, WORKER_FAILED, "%s", err);
        return;
    }
    n += nx;
    argv[n++] = x->script;
    argv[n++] = x->dustdemd;
    argv[n++] = s->w.dir;
    /* run options after the script's own: the daemon's checkpoint defaults
     * where the scene sets none (as the local workers do), and a
     * progress.json as fresh as the daemon looks at it */
    char every[64], keep[32], prog[48];
    const proto_run_options *ro = &s->w.run;
    if (ro->checkpoint_every_steps == 0 && isnan(ro->checkpoint_every_seconds)) {
        snprintf(every, sizeof every, "--checkpoint-every-seconds=%.17g", s->w.checkpoint_every_s);
        argv[n++] = every;
    }
    if (ro->checkpoint_keep == 0 && s->w.checkpoint_keep > 0) {
        snprintf(keep, sizeof keep, "--keep=%d", s->w.checkpoint_keep);
        argv[n++] = keep;
    }
    /* what the finished run keeps, as with the local workers (final.h) */
    char keepf[48];
    snprintf(keepf, sizeof keepf, "--keep-finished=%s", final_policy_name(s->w.keep_finished));
    argv[n++] = keepf;
    snprintf(prog, sizeof prog, "--progress-every=%g", x->cfg.poll < 1.0 ? 1.0 : (x->cfg.poll > 10 ? 10 : x->cfg.poll));
    argv[n++] = prog;
    /* the server's mode of the run (as the local workers): "job" remnants
     * from STATE/jobs, no "path" read, N checked once built */
    char state_arg[PATH_MAX + 16], maxp[48];
    snprintf(state_arg, sizeof state_arg, "--state=%s", x->state);
    argv[n++] = state_arg;
    if (s->w.max_particles > 0) {
        snprintf(maxp, sizeof maxp, "--max-particles=%lld", (long long)s->w.max_particles);
        argv[n++] = maxp;
    }
    argv[n] = NULL;

    /* the record first: a daemon killed during sbatch finds the job by its token */
    s->rec.attempt++;
    s->rec.submitted = false;
    s->rec.job_id[0] = '\0';
    s->rec.step_at_submit = newest_checkpoint(s->w.dir);
    s->rec.submitted_at = progress_unix_now();
    if (save_record(s) != 0)
        return; /* tried again next round */
    char id[SLURM_ID_MAX];
    bool transient = false;
    if (slurm_submit(argv, id, sizeof id, &transient, err, sizeof err) != 0) {
        /* a submission that timed out may have been accepted: look first */
        s->phase = SP_NEW;
        if (transient) {
            log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s sbatch did not get through, tried again: %s", s->w.job, err);
            return;
        }
        if (++s->refusals >= SLURM_SBATCH_REFUSALS) {
            slurm_exec_end_slot(x, i, WORKER_FAILED, "Slurm refused the job %d times: %s", s->refusals, err);
            return;
        }
        log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s sbatch refused it (%d of %d): %s", s->w.job, s->refusals,
                SLURM_SBATCH_REFUSALS, err);
        return;
    }
    snprintf(s->slurm_id, sizeof s->slurm_id, "%s", id);
    snprintf(s->rec.job_id, sizeof s->rec.job_id, "%s", id);
    s->rec.submitted = true;
    save_record(s); /* if this fails, the token still finds the job */
    s->phase = SP_ACTIVE;
    s->seen = false;
    s->ended_rounds = 0;
    s->refusals = 0;
    char from[64] = "";
    if (s->rec.step_at_submit >= 0)
        snprintf(from, sizeof from, ", resumes from its checkpoint of step %" PRId64, s->rec.step_at_submit);
    log_job(LOG_LEVEL_INFO, s->w.dir, "job=%s submitted to Slurm as job %s (attempt %d, --time=%d min [%s], %d CPU%s%s)",
            s->w.job, id, s->rec.attempt, limit, why, x->cfg.cpus, x->cfg.cpus == 1 ? "" : "s", from);
    snprintf(s->tp.note, sizeof s->tp.note, "Slurm job %s submitted", id);
    publish(x, s);
}

/* What Slurm already runs of this job, else submit.  Needs a listing. */
void slurm_exec_adopt_or_submit(slurm_exec *x, int i, const slurm_listing *L, bool cancel)
{
    sslot *s = &x->slots[i];
    char err[1024], token[SLURM_TOKEN_MAX];
    slurm_exec_token(x, s->w.job, token, sizeof token);
    slurm_record rec;
    int rr = slurm_record_read(s->w.dir, &rec, err, sizeof err);
    if (rr < 0)
        log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s %s; looking for its Slurm job by its comment", s->w.job, err);
    if (rr != 0)
        memset(&rec, 0, sizeof rec), rec.step_at_submit = -1;
    s->rec = rec;
    snprintf(s->rec.token, sizeof s->rec.token, "%s", token);
    const slurm_job_entry *recorded = rec.job_id[0] ? slurm_listing_find(L, rec.job_id) : NULL;
    if (recorded != NULL && strcmp(recorded->comment, token) != 0)
        recorded = NULL; /* an id Slurm has given to another job since */
    const slurm_job_entry *pick = recorded != NULL && !slurm_state_terminal(recorded->state) ? recorded : NULL;
    for (size_t k = 0; k < L->n && pick == NULL; k++)
        if (strcmp(L->v[k].comment, token) == 0 && !slurm_state_terminal(L->v[k].state))
            pick = &L->v[k];
    if (pick != NULL) {
        snprintf(s->slurm_id, sizeof s->slurm_id, "%s", pick->id);
        slurm_exec_cancel_duplicates(s, L); /* never two live copies */
        s->phase = SP_ACTIVE;
        s->seen = true;
        s->ended_rounds = 0;
        if (strcmp(rec.job_id, pick->id) != 0 || !rec.submitted) {
            snprintf(s->rec.job_id, sizeof s->rec.job_id, "%s", pick->id);
            s->rec.submitted = true;
            save_record(s);
            log_job(LOG_LEVEL_NOTICE, s->w.dir, "job=%s adopted Slurm job %s (%s), found by its comment", s->w.job,
                    pick->id, pick->state);
        } else {
            log_job(LOG_LEVEL_NOTICE, s->w.dir, "job=%s adopted Slurm job %s (%s)", s->w.job, pick->id, pick->state);
        }
        return;
    }
    if (rec.job_id[0] != '\0' && rec.submitted) {
        /* it ended while nobody watched, Slurm forgot it (or gave its id to
         * another job), or the listing missed it: the next round asks
         * scontrol, then judges the folder */
        snprintf(s->slurm_id, sizeof s->slurm_id, "%s", rec.job_id);
        s->phase = SP_ACTIVE;
        s->seen = recorded != NULL;
        s->ended_rounds = 1; /* a first look: the next listing decides */
        return;
    }
    if (cancel) {
        slurm_exec_end_slot(x, i, WORKER_CANCELLED, "cancelled before it reached Slurm");
        return;
    }
    /* "submitting" with no id: an sbatch whose answer was lost may have
     * been accepted; its token must be missing from two listings in a row
     * (one may be blank or partial) before the job is submitted */
    if (rr == 0 && !rec.submitted && ++s->unlisted_rounds < 2)
        return;
    s->phase = SP_SUBMIT;
}

/* -------------------------------------------------------------- ending */

/* The slot's Slurm job is not alive in this round's listing L (e: its
 * entry, NULL when not listed with its token).  Done, failed, or -- once
 * scontrol confirms that it has ended or is gone -- submitted again. */
void slurm_exec_judge_end(slurm_exec *x, int i, const slurm_listing *L, const slurm_job_entry *e, bool cancel)
{
    sslot *s = &x->slots[i];
    const char *state = e != NULL ? e->state : "(no longer listed)";
    progress_record pr;
    char err[512];
    bool have = progress_file_read(s->w.dir, &pr, err, sizeof err) == 0;
    bool current = have && strcmp(pr.slurm_job_id, s->slurm_id) == 0;
    slurm_exec_update_progress(x, i, NULL);
    /* a result first: a run that had finished when the scancel reached it
     * (at its `end`, a SIGTERM exits as done) is done, not cancelled */
    if (file_exists(s->w.dir, "result.json")) {
        if (have && pr.state == PROGRESS_DONE && pr.message[0])
            slurm_exec_end_slot(x, i, WORKER_DONE, "%s", pr.message);
        else
            slurm_exec_end_slot(x, i, WORKER_DONE, "finished (Slurm job %s)", s->slurm_id);
        return;
    }
    if (cancel) {
        slurm_exec_end_slot(x, i, WORKER_CANCELLED, "cancelled at step %" PRId64 " (Slurm job %s %s)", s->tp.step,
                            s->slurm_id, state);
        return;
    }
    if (current && pr.state == PROGRESS_FAILED &&
        (pr.exit_status == DUSTDEMD_EXIT_USAGE || pr.exit_status == DUSTDEMD_EXIT_SIMULATION)) {
        slurm_exec_end_slot(x, i, WORKER_FAILED, "%s (dustdemd run exit %d in Slurm job %s)", pr.message,
                            pr.exit_status, s->slurm_id);
        return;
    }
    /* An unexpected end: seen twice before it counts (a requeue in passing),
     * then confirmed by scontrol (squeue may have printed a blank or
     * partial listing) */
    if (++s->ended_rounds < 2)
        return;
    slurm_job_detail d;
    confirm k = slurm_exec_confirm(x, s->slurm_id, s->rec.token, &d);
    if (k == CONFIRM_UNKNOWN) {
        s->ended_rounds = 1; /* asked again next round */
        return;
    }
    if (k == CONFIRM_LIVE) {
        s->ended_rounds = 0; /* alive: followed on, never submitted again */
        if (e == NULL && !s->unlisted_warned) {
            s->unlisted_warned = true;
            log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s Slurm job %s is %s to scontrol but missing from squeue's "
                                                 "listing: followed on, not submitted again", s->w.job, s->slurm_id,
                    d.state);
        }
        slurm_job_entry pe;
        entry_of(&d, &pe);
        slurm_exec_cancel_duplicates(s, L);
        slurm_exec_update_progress(x, i, &pe);
        return;
    }
    if (e == NULL && d.state[0])
        state = d.state;
    /* another live Slurm job of it (submitted while a listing missed the
     * first): adopted rather than a third one submitted */
    const slurm_job_entry *o = other_live(s, L);
    if (o != NULL) {
        log_job(LOG_LEVEL_NOTICE, s->w.dir, "job=%s Slurm job %s %s; adopted Slurm job %s (%s), found by its comment",
                s->w.job, s->slurm_id, state, o->id, o->state);
        snprintf(s->slurm_id, sizeof s->slurm_id, "%s", o->id);
        snprintf(s->rec.job_id, sizeof s->rec.job_id, "%s", o->id);
        s->rec.submitted = true;
        save_record(s);
        s->seen = true;
        s->ended_rounds = 0;
        slurm_exec_cancel_duplicates(s, L);
        slurm_exec_update_progress(x, i, o);
        return;
    }
    char why[PROTO_TEXT_MAX];
    snprintf(why, sizeof why, "Slurm job %s ended %s%s%s%s%s%s", s->slurm_id, state, d.exit_code[0] ? " (exit " : "",
             d.exit_code, d.exit_code[0] ? ")" : "", d.reason[0] && strcmp(d.reason, "None") ? ", reason " : "",
             d.reason[0] && strcmp(d.reason, "None") ? d.reason : "");
    char last[PROGRESS_MESSAGE_MAX + 96];
    if (current && pr.message[0])
        snprintf(last, sizeof last, "the run said: %s", pr.message);
    else if (!current)
        snprintf(last, sizeof last, "nothing from the run in %.300s/progress.json: did node %.64s see the folder? (the "
                                    "state directory must be on a filesystem the nodes share; see slurm.out)",
                 s->w.dir, d.host[0] ? d.host : e != NULL && e->host[0] ? e->host : "?");
    else
        snprintf(last, sizeof last, "see %.400s/slurm.out", s->w.dir);
    int64_t newest = newest_checkpoint(s->w.dir);
    if (newest > s->rec.step_at_submit)
        s->rec.strikes = 0; /* it got further: ends that make progress never fail a job */
    s->rec.strikes++;
    if (s->rec.strikes > x->cfg.retries) {
        slurm_exec_end_slot(x, i, WORKER_FAILED, "%s; %d submission%s in a row made no progress (slurm-retries %d); %s",
                            why, s->rec.strikes, s->rec.strikes == 1 ? "" : "s", x->cfg.retries, last);
        save_record(s);
        return;
    }
    log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s %s without a result; %s; submitted again (%d of %d without "
                                         "progress; it resumes from its newest checkpoint)",
            s->w.job, why, last, s->rec.strikes, x->cfg.retries);
    s->slurm_id[0] = '\0';
    s->phase = SP_SUBMIT;
    slurm_exec_submit(x, i);
}

