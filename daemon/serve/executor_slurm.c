/*
 * executor_slurm.c -- `--executor slurm`: each job is one Slurm batch job
 * (executor.h).  Slurm is the distributed engine; this file only submits,
 * watches, cancels and re-adopts.
 *
 * The job: `sbatch --parsable` of the fixed script deploy/slurm/
 * dustdem-job.sh (compiled in, written to STATE/slurm/dustdem-job.sh at
 * start; sbatch copies it to the controller), with arguments only --
 * DUSTDEMD JOBDIR -- and options the server builds from its own
 * configuration and the job id (the safe alphabet [A-Za-z0-9_-]): no byte
 * a client sent reaches a shell or the script's text; names (labels) never
 * reach Slurm at all.  The script runs `dustdemd run scene.json
 * --resume-or-start` in the job folder, checkpoints on the USR1 that
 * --signal=B:USR1@MARGIN sends before the time limit, and requeues itself.
 *
 * Identity: every submission carries --comment=dustdem:<instance>:<id>
 * (the instance token is STATE/slurm/instance, made once) and
 * --job-name=dustdem-<id>; the folder's slurm.json records "submitting"
 * before sbatch and the Slurm job id after it (slurm_cmd.h).  Starting a
 * job (at submission, or for every unfinished job when the daemon starts
 * again, even after SIGKILL) first adopts what Slurm already runs: the
 * recorded id if Slurm still has it, else a live job with the token (the
 * daemon died between sbatch and the record), and only then submits.  Two
 * live Slurm jobs of one dustdem job are never kept: every round the extra
 * one is cancelled, the followed (recorded) one kept (cancel_duplicates).
 * Slurm reuses ids: a listed id is the job's only with its token as the
 * comment (slurm_listing_find_ours); one with another comment counts as not
 * listed and is never scancelled.  squeue may print a blank or partial
 * listing: nothing is taken for gone, resubmitted or left uncancelled on
 * its word before scontrol show job has confirmed it (confirm_job).
 *
 * One thread does all of it, every --slurm-poll seconds (at once on a
 * command): one squeue listing of the user's jobs, then per slot
 *   new      adopt, or submit
 *   active   Slurm's state and the run's DIR/progress.json become the
 *            slot's progress (EV_CHECKPOINT when the run wrote a newer
 *            checkpoint); a cancel sends scancel (to a job confirmed ours)
 *   ended    (a terminal state, or no longer listed) result.json: done;
 *            the run recorded exit 2 or 3 (bad input, simulation failed):
 *            failed with its message, never again; anything else (the
 *            batch script killed, TIMEOUT without requeue, exit 1, a
 *            purged job) is submitted again -- it resumes from its newest
 *            checkpoint -- until --slurm-retries submissions in a row have
 *            made no progress, then failed.  An unexpected end must be
 *            seen in two listings in a row, and confirmed by scontrol,
 *            before anything is resubmitted (a job Slurm is requeueing may
 *            pass through a state that looks final).
 *   forget   a job the server will not run again (cancelled while queued,
 *            while the daemon was down, or in a slot): its live Slurm jobs
 *            (by token, and the recorded id confirmed ours) are cancelled
 *            until two rounds find none (forget_round).
 * The loop never waits for Slurm: commands are flags, progress a copy
 * under the mutex, ends one preallocated event each (as in workers.c).
 */
#define _GNU_SOURCE

#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/vfs.h>
#include <time.h>
#include <unistd.h>

#include "checkpoint.h"
#include "executor_ops.h"
#include "exit_status.h"
#include "files.h"
#include "final.h"
#include "jobs.h"
#include "log.h"
#include "progress.h"
#include "progress_file.h"
#include "slurm_cmd.h"
#include "slurm_script.h" /* generated from deploy/slurm/dustdem-job.sh */
#include "proc.h"

#define SLURM_SUBDIR "slurm"
#define SLURM_SCRIPT_NAME "dustdem-job.sh"
#define SLURM_INSTANCE_NAME "instance"
#define SLURM_SBATCH_REFUSALS 3   /* refusals (not timeouts) before a job fails */
#define SLURM_MAX_ARGS 96
#define SLURM_WARN_EVERY_S 60.0   /* a failing squeue is logged at most this often */
#define SLURM_MIN_LIMIT_MIN 5     /* "auto" never asks for less, minutes */
#define SLURM_DUP_MEMORY 4        /* extra Slurm jobs of one job whose scancel a slot remembers */
#define SLURM_FORGET_ASK 8        /* scontrol look-ups of forgotten jobs a round */

typedef enum sphase {
    SP_IDLE = 0, /* no job */
    SP_NEW,      /* just started: adopt or submit */
    SP_SUBMIT,   /* submit (nothing of it lives on Slurm) */
    SP_ACTIVE    /* on Slurm as slurm_id */
} sphase;

typedef struct sslot {
    /* shared with the loop, under the executor's lock */
    bool busy;              /* from start to the end event */
    bool fresh;             /* started, not yet taken by the thread */
    bool cancel, stop;
    worker_job job;
    event *end_ev;
    job_progress progress;
    bool progress_valid;
    /* the thread's own */
    sphase phase;
    worker_job w;
    slurm_record rec;       /* what slurm.json says (as the thread last wrote it) */
    char slurm_id[SLURM_ID_MAX];
    bool seen;              /* slurm_id was in a listing since it was submitted or adopted */
    int ended_rounds;       /* listings in a row showing it ended without an explanation */
    int unlisted_rounds;    /* SP_NEW: listings in a row without a job a "submitting" record may have */
    bool unlisted_warned;   /* said once that squeue misses slurm_id while scontrol has it */
    int refusals;
    bool cancel_sent;
    char dup_sent[SLURM_DUP_MEMORY][SLURM_ID_MAX]; /* extra copies already sent scancel */
    int n_dup;
    int64_t reported_ckpt;
    job_progress tp;
} sslot;

typedef struct slurm_exec {
    executor_config cfg;
    char state[PATH_MAX];
    char script[PATH_MAX + 64];
    char dustdemd[PATH_MAX];
    char instance[16];
    char uid[24];
    events *ev;
    int n;
    sslot *slots;
    pthread_t thread;
    bool started;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    bool quit, wake;
    struct forget_entry *forget;
    size_t n_forget, cap_forget;
    double last_list_warning, last_show_warning;
} slurm_exec;

/* A job the server will not run again: its live Slurm jobs are cancelled,
 * round after round, until two listings in a row show none. */
typedef struct forget_entry {
    char job[PROTO_JOB_ID_MAX + 1];
    char dir[PATH_MAX];
    int clean;    /* rounds in a row that found nothing alive of it */
    bool id_done; /* scontrol said its recorded Slurm job has ended, is gone or is not its own */
} forget_entry;

/* ---------------------------------------------------------------- options */

static bool word_ok(const char *s, const char *alphabet)
{
    return strspn(s, alphabet) == strlen(s);
}

#define NAME_CHARS "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.,-"

int executor_slurm_check(const executor_config *c, char *err, size_t errlen)
{
    if (c->partition[0] && !word_ok(c->partition, NAME_CHARS)) {
        snprintf(err, errlen, "slurm-partition may hold only letters, digits and _.,- (got '%.60s')", c->partition);
        return -1;
    }
    if (c->account[0] && !word_ok(c->account, NAME_CHARS)) {
        snprintf(err, errlen, "slurm-account may hold only letters, digits and _.,- (got '%.60s')", c->account);
        return -1;
    }
    if (strcmp(c->time, "auto") != 0) {
        char *end = NULL;
        long v = strtol(c->time, &end, 10);
        if (c->time[0] == '\0' || *end != '\0' || !word_ok(c->time, "0123456789") || v < 1 || v > 5256000) {
            snprintf(err, errlen, "slurm-time must be auto or whole minutes in [1, 5256000], got '%.30s'", c->time);
            return -1;
        }
    }
    if (c->dustdemd[0] != '\0') {
        if (c->dustdemd[0] != '/') {
            snprintf(err, errlen, "slurm-dustdemd must be an absolute path (the nodes run it), got '%.200s'",
                     c->dustdemd);
            return -1;
        }
        for (const char *p = c->dustdemd; *p; p++)
            if ((unsigned char)*p < 32) {
                snprintf(err, errlen, "slurm-dustdemd holds a control character");
                return -1;
            }
    }
    char buf[sizeof c->sbatch_args];
    memcpy(buf, c->sbatch_args, sizeof buf);
    const char *words[SLURM_MAX_ARGS];
    int n;
    return slurm_sbatch_args_split(buf, words, SLURM_MAX_ARGS, &n, err, errlen);
}

/* ------------------------------------------------------------- time limit */

/* The time limit of one Slurm job of this scene, minutes: --slurm-time, or
 * "auto": 1.5 times the cost model's wall time (particles x steps over
 * --slurm-rate x CPUs) plus the signal margin twice and 5 minutes, capped
 * at --slurm-time-max.  A run longer than its limit is no failure: it
 * checkpoints and requeues itself, window after window. */
static int time_limit(const slurm_exec *x, const dust_scene *scene)
{
    if (strcmp(x->cfg.time, "auto") != 0)
        return atoi(x->cfg.time);
    dust_scene r = *scene;
    char err[256];
    if (dust_scene_resolve(&r, err, sizeof err) != DUST_OK)
        return x->cfg.time_max;
    double dt = r.time_step * dust_time_unit(&r.material);
    double steps = dt > 0 ? r.stop.max_time / dt : 1e12;
    double est = jobs_estimate_particles(scene) * steps / (x->cfg.rate * (double)x->cfg.cpus);
    double minutes = ceil((1.5 * est + 2.0 * x->cfg.signal_margin + 300.0) / 60.0);
    if (!(minutes < (double)x->cfg.time_max))
        return x->cfg.time_max;
    return minutes < SLURM_MIN_LIMIT_MIN ? SLURM_MIN_LIMIT_MIN : (int)minutes;
}

/* USR1 this many seconds before the limit: the margin, at most half the
 * window. */
static int signal_margin(const slurm_exec *x, int limit_min)
{
    double m = x->cfg.signal_margin, half = 30.0 * limit_min;
    return (int)(m < half ? m : half);
}

/* ---------------------------------------------------------------- helpers */

static void make_token(const slurm_exec *x, const char *job_id, char *tok, size_t cap)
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

static void forget_add(slurm_exec *x, const forget_entry *from, const char *job_id, const char *dir, bool now);

/* Ends the slot's job: exactly one EV_WORKER_END.  A cancelled job is also
 * forgotten (forget_round): whatever Slurm job of it a listing missed is
 * cancelled when one shows it. */
static void end_slot(slurm_exec *x, int i, worker_end end, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static void end_slot(slurm_exec *x, int i, worker_end end, const char *fmt, ...)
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
        forget_add(x, NULL, s->w.job, s->w.dir, false);
}

/* The run's progress.json (any attempt's numbers; its rate only while
 * this Slurm job runs it) and Slurm's word, into the slot's progress. */
static void update_progress(slurm_exec *x, int i, const slurm_job_entry *e)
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

static void cancel_job(const sslot *s, const char *id, const char *why)
{
    char err[PROC_ERR_MAX + 64];
    if (slurm_cancel(id, err, sizeof err) != 0)
        log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s scancel %s (%s) failed: %s", s->w.job, id, why, err);
    else
        log_job(LOG_LEVEL_INFO, s->w.dir, "job=%s scancel %s: %s", s->w.job, id, why);
}

typedef enum confirm {
    CONFIRM_UNKNOWN = 0, /* scontrol did not answer: conclude nothing */
    CONFIRM_LIVE,        /* this job's (its comment, our user), not in a terminal state */
    CONFIRM_ENDED,       /* this job's, in a terminal state (d says how) */
    CONFIRM_GONE         /* Slurm does not know the id, or knows it as another job's */
} confirm;

/* What scontrol says of Slurm job id, asked before anything is concluded
 * from its absence in a listing (squeue may print a blank or partial one)
 * and before a job missing from it is cancelled.  An id Slurm has given to
 * a job without this token (ids are reused) is GONE, d cleared. */
static confirm confirm_job(slurm_exec *x, const char *id, const char *token, slurm_job_detail *d)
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

/* A listing entry made of what scontrol said, for update_progress. */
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
static void cancel_duplicates(sslot *s, const slurm_listing *L)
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
        cancel_job(s, o->id, why);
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

static void submit(slurm_exec *x, int i)
{
    sslot *s = &x->slots[i];
    int limit = time_limit(x, &s->w.scene);
    int margin = signal_margin(x, limit);
    char name[PROTO_JOB_ID_MAX + 32], comment[SLURM_TOKEN_MAX + 16], chdir[PATH_MAX + 16], output[PATH_MAX + 32];
    char signal[48], time[32], cpus[32], partition[160], account[160], extra[sizeof x->cfg.sbatch_args];
    const char *argv[SLURM_MAX_ARGS * 2];
    int n = 0;
    snprintf(name, sizeof name, "--job-name=dustdem-%s", s->w.job);
    make_token(x, s->w.job, s->rec.token, sizeof s->rec.token);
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
        end_slot(x, i, WORKER_FAILED, "%s", err);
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
            end_slot(x, i, WORKER_FAILED, "Slurm refused the job %d times: %s", s->refusals, err);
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
    log_job(LOG_LEVEL_INFO, s->w.dir, "job=%s submitted to Slurm as job %s (attempt %d, --time=%d min, %d CPU%s%s)",
            s->w.job, id, s->rec.attempt, limit, x->cfg.cpus, x->cfg.cpus == 1 ? "" : "s", from);
    snprintf(s->tp.note, sizeof s->tp.note, "Slurm job %s submitted", id);
    publish(x, s);
}

/* What Slurm already runs of this job, else submit.  Needs a listing. */
static void adopt_or_submit(slurm_exec *x, int i, const slurm_listing *L, bool cancel)
{
    sslot *s = &x->slots[i];
    char err[1024], token[SLURM_TOKEN_MAX];
    make_token(x, s->w.job, token, sizeof token);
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
        cancel_duplicates(s, L); /* never two live copies */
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
        end_slot(x, i, WORKER_CANCELLED, "cancelled before it reached Slurm");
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
static void judge_end(slurm_exec *x, int i, const slurm_listing *L, const slurm_job_entry *e, bool cancel)
{
    sslot *s = &x->slots[i];
    const char *state = e != NULL ? e->state : "(no longer listed)";
    progress_record pr;
    char err[512];
    bool have = progress_file_read(s->w.dir, &pr, err, sizeof err) == 0;
    bool current = have && strcmp(pr.slurm_job_id, s->slurm_id) == 0;
    update_progress(x, i, NULL);
    /* a result first: a run that had finished when the scancel reached it
     * (at its `end`, a SIGTERM exits as done) is done, not cancelled */
    if (file_exists(s->w.dir, "result.json")) {
        if (have && pr.state == PROGRESS_DONE && pr.message[0])
            end_slot(x, i, WORKER_DONE, "%s", pr.message);
        else
            end_slot(x, i, WORKER_DONE, "finished (Slurm job %s)", s->slurm_id);
        return;
    }
    if (cancel) {
        end_slot(x, i, WORKER_CANCELLED, "cancelled at step %" PRId64 " (Slurm job %s %s)", s->tp.step, s->slurm_id,
                 state);
        return;
    }
    if (current && pr.state == PROGRESS_FAILED &&
        (pr.exit_status == DUSTDEMD_EXIT_USAGE || pr.exit_status == DUSTDEMD_EXIT_SIMULATION)) {
        end_slot(x, i, WORKER_FAILED, "%s (dustdemd run exit %d in Slurm job %s)", pr.message, pr.exit_status,
                 s->slurm_id);
        return;
    }
    /* An unexpected end: seen twice before it counts (a requeue in passing),
     * then confirmed by scontrol (squeue may have printed a blank or
     * partial listing) */
    if (++s->ended_rounds < 2)
        return;
    slurm_job_detail d;
    confirm k = confirm_job(x, s->slurm_id, s->rec.token, &d);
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
        cancel_duplicates(s, L);
        update_progress(x, i, &pe);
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
        cancel_duplicates(s, L);
        update_progress(x, i, o);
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
        end_slot(x, i, WORKER_FAILED, "%s; %d submission%s in a row made no progress (slurm-retries %d); %s", why,
                 s->rec.strikes, s->rec.strikes == 1 ? "" : "s", x->cfg.retries, last);
        save_record(s);
        return;
    }
    log_job(LOG_LEVEL_WARNING, s->w.dir, "job=%s %s without a result; %s; submitted again (%d of %d without "
                                         "progress; it resumes from its newest checkpoint)",
            s->w.job, why, last, s->rec.strikes, x->cfg.retries);
    s->slurm_id[0] = '\0';
    s->phase = SP_SUBMIT;
    submit(x, i);
}

/* -------------------------------------------------------------- the round */

typedef struct slot_cmd {
    bool busy, cancel, stop;
} slot_cmd;

static void slot_round(slurm_exec *x, int i, const slurm_listing *L, bool listed, slot_cmd c)
{
    sslot *s = &x->slots[i];
    if (s->phase == SP_IDLE)
        return;
    if (c.stop) {
        if (s->phase == SP_ACTIVE)
            end_slot(x, i, WORKER_STOPPED, "left to run on Slurm as job %s while the daemon is down; re-adopted when "
                                           "it starts", s->slurm_id);
        else
            end_slot(x, i, WORKER_STOPPED, "interrupted by a daemon shutdown before it reached Slurm");
        return;
    }
    if (s->phase == SP_NEW) {
        if (!listed)
            return;
        adopt_or_submit(x, i, L, c.cancel);
    }
    if (s->phase == SP_SUBMIT) {
        if (c.cancel) {
            end_slot(x, i, WORKER_CANCELLED, "cancelled before it reached Slurm");
            return;
        }
        submit(x, i);
        return; /* this round's listing predates the submission */
    }
    if (s->phase != SP_ACTIVE || !listed)
        return; /* nothing is decided, nor cancelled, without a listing */
    /* its entry only under its id and with its token: an id Slurm has
     * given to another job since counts as not listed */
    const slurm_job_entry *e = slurm_listing_find_ours(L, s->slurm_id, s->rec.token);
    if (e != NULL) {
        s->seen = true;
        s->unlisted_warned = false;
    }
    bool live = e != NULL && !slurm_state_terminal(e->state);
    if (c.cancel && !s->cancel_sent) {
        /* scancel what is ours: the followed job when the listing or
         * scontrol says it is (never an id another job holds now), and any
         * other live Slurm job with its token */
        slurm_job_detail d;
        confirm k = live ? CONFIRM_LIVE : confirm_job(x, s->slurm_id, s->rec.token, &d);
        if (k == CONFIRM_UNKNOWN)
            return; /* asked again next round */
        if (k == CONFIRM_LIVE)
            cancel_job(s, s->slurm_id, "cancelled by a client");
        for (size_t j = 0; j < L->n; j++)
            if (strcmp(L->v[j].comment, s->rec.token) == 0 && strcmp(L->v[j].id, s->slurm_id) != 0 &&
                !slurm_state_terminal(L->v[j].state))
                cancel_job(s, L->v[j].id, "cancelled by a client (another Slurm job of it)");
        s->cancel_sent = true;
        if (k != CONFIRM_LIVE) {
            judge_end(x, i, L, e, true);
            return;
        }
    }
    if (live) {
        s->ended_rounds = 0;
        if (!c.cancel)
            cancel_duplicates(s, L);
        update_progress(x, i, e);
        return;
    }
    if (e == NULL && !s->seen && !c.cancel && progress_unix_now() - s->rec.submitted_at < 120.0)
        return; /* just submitted and not listed yet */
    judge_end(x, i, L, e, c.cancel);
}

/* Cancels the live Slurm jobs of forgotten (cancelled) dustdem jobs: any
 * listed with the job's token, and the one its slurm.json names when
 * scontrol says it is the job's and alive (a listing may miss it; an id
 * another job holds now is left alone).  An entry stays until two rounds in
 * a row found nothing alive of it.  scontrol is asked at most
 * SLURM_FORGET_ASK times a round (a daemon starting on a state with
 * thousands of cancelled jobs forgets them all), once per recorded id that
 * it says is over. */
static void forget_round(slurm_exec *x, forget_entry *f, size_t n, const slurm_listing *L)
{
    int ask = SLURM_FORGET_ASK;
    for (size_t k = 0; k < n; k++) {
        char token[SLURM_TOKEN_MAX], err[PROC_ERR_MAX + 64];
        make_token(x, f[k].job, token, sizeof token);
        bool found = false;
        for (size_t j = 0; j < L->n; j++)
            if (strcmp(L->v[j].comment, token) == 0 && !slurm_state_terminal(L->v[j].state)) {
                found = true;
                int rc = slurm_cancel(L->v[j].id, err, sizeof err);
                log_msg(rc == 0 ? LOG_LEVEL_NOTICE : LOG_LEVEL_WARNING,
                        "job=%s is cancelled but its Slurm job %s was still %s: scancel %s%s", f[k].job, L->v[j].id,
                        L->v[j].state, rc == 0 ? "sent" : "failed: ", rc == 0 ? "" : err);
            }
        slurm_record rec;
        if (!f[k].id_done && f[k].dir[0] && slurm_record_read(f[k].dir, &rec, err, sizeof err) == 0 &&
            rec.job_id[0] && slurm_listing_find_ours(L, rec.job_id, token) == NULL) {
            if (ask <= 0) {
                f[k].clean = 0; /* asked in a later round */
                continue;
            }
            ask--;
            slurm_job_detail d;
            confirm c = confirm_job(x, rec.job_id, token, &d);
            found = found || c == CONFIRM_LIVE || c == CONFIRM_UNKNOWN;
            f[k].id_done = c == CONFIRM_GONE || c == CONFIRM_ENDED;
            if (c == CONFIRM_LIVE) {
                int rc = slurm_cancel(rec.job_id, err, sizeof err);
                log_msg(rc == 0 ? LOG_LEVEL_NOTICE : LOG_LEVEL_WARNING,
                        "job=%s is cancelled but its Slurm job %s was still %s: scancel %s%s", f[k].job, rec.job_id,
                        d.state, rc == 0 ? "sent" : "failed: ", rc == 0 ? "" : err);
            }
        }
        f[k].clean = found ? 0 : f[k].clean + 1;
    }
}

/* Queues a job for forget_round (takes the lock): from (an entry of a
 * round, queued again), else job_id and dir (may be NULL); now: a round at
 * once (else at the next poll). */
static void forget_add(slurm_exec *x, const forget_entry *from, const char *job_id, const char *dir, bool now)
{
    pthread_mutex_lock(&x->lock);
    if (x->n_forget == x->cap_forget) {
        size_t cap = x->cap_forget ? 2 * x->cap_forget : 16;
        void *nv = realloc(x->forget, cap * sizeof *x->forget);
        if (nv == NULL) {
            pthread_mutex_unlock(&x->lock);
            log_msg(LOG_LEVEL_ERROR, "job=%s: out of memory; a Slurm job of it may still run",
                    from != NULL ? from->job : job_id);
            return;
        }
        x->forget = nv;
        x->cap_forget = cap;
    }
    forget_entry *f = &x->forget[x->n_forget++];
    if (from != NULL) {
        *f = *from;
    } else {
        memset(f, 0, sizeof *f);
        snprintf(f->job, sizeof f->job, "%s", job_id);
        snprintf(f->dir, sizeof f->dir, "%s", dir != NULL ? dir : "");
    }
    if (now) {
        x->wake = true;
        pthread_cond_signal(&x->cond);
    }
    pthread_mutex_unlock(&x->lock);
}

static void *slurm_thread(void *arg)
{
    slurm_exec *x = arg;
    slot_cmd *cmd = calloc((size_t)x->n, sizeof *cmd);
    pthread_mutex_lock(&x->lock);
    while (!x->quit && cmd != NULL) {
        bool any = false;
        for (int i = 0; i < x->n; i++) {
            sslot *s = &x->slots[i];
            if (s->fresh) {
                s->fresh = false;
                s->w = s->job;
                s->phase = SP_NEW;
                s->slurm_id[0] = '\0';
                s->seen = s->cancel_sent = s->unlisted_warned = false;
                s->ended_rounds = s->refusals = s->unlisted_rounds = s->n_dup = 0;
                s->reported_ckpt = PROTO_NONE;
                workers_progress_init(&s->tp);
                memset(&s->rec, 0, sizeof s->rec);
            }
            cmd[i].busy = s->busy;
            cmd[i].cancel = s->cancel;
            cmd[i].stop = s->stop;
            any = any || s->busy;
        }
        size_t nf = x->n_forget;
        forget_entry *forget = x->forget;
        x->forget = NULL;
        x->n_forget = x->cap_forget = 0;
        pthread_mutex_unlock(&x->lock);

        slurm_listing L = {NULL, 0};
        bool listed = false;
        if (any || nf > 0) {
            char err[PROC_ERR_MAX + 64];
            listed = slurm_list(x->uid, &L, err, sizeof err) == 0;
            if (!listed && progress_now() - x->last_list_warning >= SLURM_WARN_EVERY_S) {
                x->last_list_warning = progress_now();
                log_msg(LOG_LEVEL_WARNING, "cannot list the Slurm jobs (nothing is decided until it works): %s", err);
            }
        }
        if (listed && nf > 0)
            forget_round(x, forget, nf, &L);
        for (size_t k = 0; k < nf; k++) /* again next round, until nothing of it is found twice */
            if (forget[k].clean < 2)
                forget_add(x, &forget[k], NULL, NULL, false);
        free(forget);
        for (int i = 0; i < x->n; i++)
            if (cmd[i].busy)
                slot_round(x, i, &L, listed, cmd[i]);
        slurm_listing_free(&L);

        pthread_mutex_lock(&x->lock);
        if (!x->wake && !x->quit) {
            struct timespec until;
            clock_gettime(CLOCK_REALTIME, &until);
            double t = (double)until.tv_sec + 1e-9 * (double)until.tv_nsec + x->cfg.poll;
            until.tv_sec = (time_t)t;
            until.tv_nsec = (long)((t - floor(t)) * 1e9);
            pthread_cond_timedwait(&x->cond, &x->lock, &until);
        }
        x->wake = false;
    }
    pthread_mutex_unlock(&x->lock);
    free(cmd);
    return NULL;
}

/* ----------------------------------------------------------- the interface */

static void wake(slurm_exec *x)
{
    x->wake = true;
    pthread_cond_signal(&x->cond);
}

static void slurm_destroy(void *self)
{
    slurm_exec *x = self;
    if (x == NULL)
        return;
    if (x->started) {
        pthread_mutex_lock(&x->lock);
        x->quit = true;
        wake(x);
        pthread_mutex_unlock(&x->lock);
        pthread_join(x->thread, NULL);
    }
    for (int i = 0; i < x->n; i++)
        events_free(x->slots[i].end_ev);
    pthread_cond_destroy(&x->cond);
    pthread_mutex_destroy(&x->lock);
    free(x->forget);
    free(x->slots);
    free(x);
}

static void slurm_describe(const void *self, char *buf, size_t cap)
{
    const slurm_exec *x = self;
    snprintf(buf, cap, "slurm: up to %d jobs at once, partition %s, account %s, --time %s%s (max %d min), %d CPU%s per "
                       "job, USR1 %g s before the limit, dustdemd on the nodes %s, poll %g s",
             x->n, x->cfg.partition[0] ? x->cfg.partition : "(default)", x->cfg.account[0] ? x->cfg.account : "(default)",
             x->cfg.time, strcmp(x->cfg.time, "auto") ? " min" : "", x->cfg.time_max, x->cfg.cpus,
             x->cfg.cpus == 1 ? "" : "s", x->cfg.signal_margin, x->dustdemd, x->cfg.poll);
}

static int slurm_count(const void *self)
{
    return ((const slurm_exec *)self)->n;
}

static int slurm_start(void *self, int i, const worker_job *j, char *err, size_t errlen)
{
    slurm_exec *x = self;
    if (i < 0 || i >= x->n) {
        snprintf(err, errlen, "no slot %d", i);
        return -1;
    }
    event *ev = events_alloc(EV_WORKER_END);
    if (ev == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    sslot *s = &x->slots[i];
    pthread_mutex_lock(&x->lock);
    if (s->busy) {
        pthread_mutex_unlock(&x->lock);
        events_free(ev);
        snprintf(err, errlen, "slot %d is busy", i);
        return -1;
    }
    s->job = *j;
    s->end_ev = ev;
    s->busy = s->fresh = true;
    s->cancel = s->stop = false;
    s->progress_valid = false;
    wake(x);
    pthread_mutex_unlock(&x->lock);
    return 0;
}

static void set_flag(slurm_exec *x, int i, bool cancel)
{
    if (i < 0 || i >= x->n)
        return;
    pthread_mutex_lock(&x->lock);
    if (cancel)
        x->slots[i].cancel = true;
    else
        x->slots[i].stop = true;
    wake(x);
    pthread_mutex_unlock(&x->lock);
}

static void slurm_cancel_slot(void *self, int i)
{
    set_flag(self, i, true);
}

static void slurm_stop(void *self, int i)
{
    set_flag(self, i, false);
}

static void slurm_checkpoint(void *self, int i)
{
    (void)self, (void)i; /* runs on Slurm checkpoint on their own cadence and before each limit */
}

static bool slurm_progress(void *self, int i, job_progress *out)
{
    slurm_exec *x = self;
    if (i < 0 || i >= x->n)
        return false;
    pthread_mutex_lock(&x->lock);
    bool ok = x->slots[i].busy && x->slots[i].progress_valid;
    if (ok)
        *out = x->slots[i].progress;
    pthread_mutex_unlock(&x->lock);
    return ok;
}

static void slurm_forget(void *self, const char *job_id, const char *dir)
{
    forget_add(self, NULL, job_id, dir, true);
}

const executor_ops executor_slurm_ops = {
    "slurm",           slurm_destroy, slurm_describe,   slurm_count,    slurm_start,
    slurm_cancel_slot, slurm_stop,    slurm_checkpoint, slurm_progress, slurm_forget,
};

/* --------------------------------------------------------------- start-up */

/* Magic numbers (statfs f_type) of filesystems that several machines
 * mount: NFS, SMB/CIFS, Lustre, GPFS, BeeGFS, CephFS, GlusterFS/FUSE,
 * PanFS, OrangeFS, AFS. */
static bool shared_filesystem(long type)
{
    static const unsigned long shared[] = {0x6969UL,     0xFE534D42UL, 0xFF534D42UL, 0x517BUL,
                                           0x0BD00BD0UL, 0x47504653UL, 0x19830326UL, 0x00C36400UL,
                                           0x65735546UL, 0xAAD7AAEAUL, 0x20030528UL, 0x5346414FUL};
    for (size_t i = 0; i < sizeof shared / sizeof shared[0]; i++)
        if ((unsigned long)type == shared[i])
            return true;
    return false;
}

/* STATE/slurm/instance: 12 characters that tell this server's Slurm jobs
 * from other servers' (made once, kept for good). */
static int load_instance(slurm_exec *x, const char *sub, char *err, size_t errlen)
{
    char *path = files_join(sub, SLURM_INSTANCE_NAME);
    char *text = NULL;
    size_t len = 0;
    int rc = -1;
    if (path != NULL && files_read_all(path, 64, &text, &len, err, errlen) == 0) {
        text[strcspn(text, "\n")] = '\0';
        if (strlen(text) == 12 && word_ok(text, "abcdefghijklmnopqrstuvwxyz0123456789")) {
            memcpy(x->instance, text, 13);
            rc = 0;
        }
    }
    free(text);
    free(path);
    if (rc == 0)
        return 0;
    jobs_random_token(x->instance, 13);
    char line[32];
    snprintf(line, sizeof line, "%s\n", x->instance);
    return files_write_atomic(sub, SLURM_INSTANCE_NAME, line, strlen(line), err, errlen);
}

void *executor_slurm_new(const executor_config *cfg, const char *state_dir, events *ev, char *err, size_t errlen)
{
    slurm_exec *x = calloc(1, sizeof *x);
    if (x == NULL) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    x->cfg = *cfg;
    x->ev = ev;
    x->n = cfg->max_jobs;
    x->last_list_warning = x->last_show_warning = -1e9;
    pthread_mutex_init(&x->lock, NULL);
    pthread_cond_init(&x->cond, NULL);
    snprintf(x->uid, sizeof x->uid, "%ld", (long)getuid());
    x->slots = calloc((size_t)x->n, sizeof *x->slots);
    if (x->slots == NULL) {
        snprintf(err, errlen, "out of memory");
        slurm_destroy(x);
        return NULL;
    }

    /* the state directory: an absolute path Slurm can be given as it is */
    if (realpath(state_dir, x->state) == NULL) {
        snprintf(err, errlen, "cannot resolve the state directory %.900s: %s", state_dir, strerror(errno));
        slurm_destroy(x);
        return NULL;
    }
    for (const char *p = x->state; *p; p++)
        if ((unsigned char)*p < 32 || *p == '%' || *p == '\\') {
            snprintf(err, errlen, "the state directory %.900s holds a character Slurm reads as a pattern or a "
                                  "control character ('%%', '\\\\'): choose another --state for the slurm executor",
                     x->state);
            slurm_destroy(x);
            return NULL;
        }
    struct statfs fs;
    if (statfs(x->state, &fs) == 0 && !shared_filesystem((long)fs.f_type))
        log_msg(LOG_LEVEL_WARNING, "the state directory %s is on a local filesystem (type 0x%lx): every Slurm node "
                                   "must see it at this path -- true for a one-node cluster, otherwise use a "
                                   "shared filesystem (NFS, Lustre, GPFS, BeeGFS, CephFS)",
                x->state, (unsigned long)fs.f_type);

    /* dustdemd on the nodes */
    if (cfg->dustdemd[0] != '\0')
        snprintf(x->dustdemd, sizeof x->dustdemd, "%s", cfg->dustdemd);
    else if (realpath("/proc/self/exe", x->dustdemd) == NULL) {
        snprintf(err, errlen, "cannot find this program's path (/proc/self/exe): give --slurm-dustdemd PATH");
        slurm_destroy(x);
        return NULL;
    }
    if (access(x->dustdemd, X_OK) != 0)
        log_msg(LOG_LEVEL_WARNING, "%s is not an executable here (%s): it must be one on the nodes", x->dustdemd,
                strerror(errno));

    /* STATE/slurm: the job script and the instance token */
    char *sub = files_join(x->state, SLURM_SUBDIR);
    if (sub == NULL || files_mkdir_p(sub, err, errlen) != 0 || load_instance(x, sub, err, errlen) != 0 ||
        files_write_atomic(sub, SLURM_SCRIPT_NAME, dustdem_job_script, sizeof dustdem_job_script, err, errlen) != 0) {
        if (sub == NULL)
            snprintf(err, errlen, "out of memory");
        free(sub);
        slurm_destroy(x);
        return NULL;
    }
    snprintf(x->script, sizeof x->script, "%s/%s", sub, SLURM_SCRIPT_NAME);
    free(sub);

    /* Slurm must answer now: a daemon that cannot reach it would only pile up jobs */
    slurm_listing L;
    char lerr[PROC_ERR_MAX + 64];
    if (slurm_list(x->uid, &L, lerr, sizeof lerr) != 0) {
        snprintf(err, errlen, "cannot reach Slurm (is SLURM_CONF right, is slurmctld up?): %s", lerr);
        slurm_destroy(x);
        return NULL;
    }
    size_t ours = 0;
    char prefix[40];
    snprintf(prefix, sizeof prefix, "dustdem:%s:", x->instance);
    for (size_t k = 0; k < L.n; k++)
        ours += strncmp(L.v[k].comment, prefix, strlen(prefix)) == 0 && !slurm_state_terminal(L.v[k].state);
    slurm_listing_free(&L);
    log_msg(LOG_LEVEL_NOTICE, "Slurm answers: %zu live Slurm job%s of this server (instance %s) to re-adopt", ours,
            ours == 1 ? "" : "s", x->instance);

    if (pthread_create(&x->thread, NULL, slurm_thread, x) != 0) {
        snprintf(err, errlen, "cannot start the Slurm thread");
        slurm_destroy(x);
        return NULL;
    }
    x->started = true;
    return x;
}
