/*
 * executor_slurm.c -- `--executor slurm`: each job is one Slurm batch job
 * (executor.h).  Slurm is the distributed engine; the executor only submits,
 * watches, cancels and re-adopts.  This file: options, the thread and its
 * rounds, the executor interface, start-up; slurm_job.c: the work on one
 * slot's Slurm job; slurm_exec.h: the state both share.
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
 * one is cancelled, the followed (recorded) one kept (slurm_exec_cancel_duplicates).
 * Slurm reuses ids: a listed id is the job's only with its token as the
 * comment (slurm_listing_find_ours); one with another comment counts as not
 * listed and is never scancelled.  squeue may print a blank or partial
 * listing: nothing is taken for gone, resubmitted or left uncancelled on
 * its word before scontrol show job has confirmed it (slurm_exec_confirm).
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
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/vfs.h>
#include <time.h>
#include <unistd.h>

#include "files.h"
#include "jobs.h"
#include "log.h"
#include "proc.h"
#include "progress.h"
#include "slurm_exec.h"
#include "slurm_script.h" /* generated from deploy/slurm/dustdem-job.sh */

#define SLURM_SUBDIR "slurm"
#define SLURM_SCRIPT_NAME "dustdem-job.sh"
#define SLURM_INSTANCE_NAME "instance"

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
            slurm_exec_end_slot(x, i, WORKER_STOPPED,
                                "left to run on Slurm as job %s while the daemon is down; re-adopted when "
                                "it starts",
                                s->slurm_id);
        else
            slurm_exec_end_slot(x, i, WORKER_STOPPED, "interrupted by a daemon shutdown before it reached Slurm");
        return;
    }
    if (s->phase == SP_NEW) {
        if (!listed)
            return;
        slurm_exec_adopt_or_submit(x, i, L, c.cancel);
    }
    if (s->phase == SP_SUBMIT) {
        if (c.cancel) {
            slurm_exec_end_slot(x, i, WORKER_CANCELLED, "cancelled before it reached Slurm");
            return;
        }
        slurm_exec_submit(x, i);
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
        confirm k = live ? CONFIRM_LIVE : slurm_exec_confirm(x, s->slurm_id, s->rec.token, &d);
        if (k == CONFIRM_UNKNOWN)
            return; /* asked again next round */
        if (k == CONFIRM_LIVE)
            slurm_exec_scancel(s, s->slurm_id, "cancelled by a client");
        for (size_t j = 0; j < L->n; j++)
            if (strcmp(L->v[j].comment, s->rec.token) == 0 && strcmp(L->v[j].id, s->slurm_id) != 0 &&
                !slurm_state_terminal(L->v[j].state))
                slurm_exec_scancel(s, L->v[j].id, "cancelled by a client (another Slurm job of it)");
        s->cancel_sent = true;
        if (k != CONFIRM_LIVE) {
            slurm_exec_judge_end(x, i, L, e, true);
            return;
        }
    }
    if (live) {
        s->ended_rounds = 0;
        if (!c.cancel)
            slurm_exec_cancel_duplicates(s, L);
        slurm_exec_update_progress(x, i, e);
        return;
    }
    if (e == NULL && !s->seen && !c.cancel && progress_unix_now() - s->rec.submitted_at < 120.0)
        return; /* just submitted and not listed yet */
    slurm_exec_judge_end(x, i, L, e, c.cancel);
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
        slurm_exec_token(x, f[k].job, token, sizeof token);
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
            confirm c = slurm_exec_confirm(x, rec.job_id, token, &d);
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
void slurm_exec_forget_add(slurm_exec *x, const forget_entry *from, const char *job_id, const char *dir, bool now)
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
                slurm_exec_forget_add(x, &forget[k], NULL, NULL, false);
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
    snprintf(buf, cap,
             "slurm: up to %d jobs at once, partition %s, account %s, --time %s%s (max %d min), %d CPU%s per "
             "job, USR1 %g s before the limit, dustdemd on the nodes %s, poll %g s",
             x->n, x->cfg.partition[0] ? x->cfg.partition : "(default)",
             x->cfg.account[0] ? x->cfg.account : "(default)", x->cfg.time, strcmp(x->cfg.time, "auto") ? " min" : "",
             x->cfg.time_max, x->cfg.cpus, x->cfg.cpus == 1 ? "" : "s", x->cfg.signal_margin, x->dustdemd, x->cfg.poll);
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
    slurm_exec_forget_add(self, NULL, job_id, dir, true);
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
