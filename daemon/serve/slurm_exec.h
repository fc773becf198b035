/*
 * slurm_exec.h -- the Slurm executor's own state and the functions its two
 * files share (executor_slurm.c: options, the thread's rounds, the
 * executor interface and start-up; slurm_job.c: one slot's Slurm job --
 * submitting, adopting, following and judging its end).  For those two
 * files only; the rest of the server sees executor.h.  How it works: the
 * header of executor_slurm.c.
 */
#ifndef DAEMON_SLURM_EXEC_H
#define DAEMON_SLURM_EXEC_H

#include <limits.h>
#include <pthread.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "executor_ops.h"
#include "slurm_cmd.h"

#define SLURM_SBATCH_REFUSALS 3   /* refusals (not timeouts) before a job fails */
#define SLURM_MAX_ARGS 96
#define SLURM_WARN_EVERY_S 60.0   /* a failing squeue is logged at most this often */
#define SLURM_MIN_LIMIT_MIN 5     /* "auto" never asks for less, minutes */
#define SLURM_CALIBRATE_MIN 3     /* finished jobs before "auto" uses their measured rate */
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

typedef enum confirm {
    CONFIRM_UNKNOWN = 0, /* scontrol did not answer: conclude nothing */
    CONFIRM_LIVE,        /* this job's (its comment, our user), not in a terminal state */
    CONFIRM_ENDED,       /* this job's, in a terminal state (d says how) */
    CONFIRM_GONE         /* Slurm does not know the id, or knows it as another job's */
} confirm;

/* slurm_job.c */
/* tok = dustdem:<instance>:<job_id>, the comment of every submission. */
void slurm_exec_token(const slurm_exec *x, const char *job_id, char *tok, size_t cap);
confirm slurm_exec_confirm(slurm_exec *x, const char *id, const char *token, slurm_job_detail *d);
void slurm_exec_end_slot(slurm_exec *x, int i, worker_end end, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void slurm_exec_update_progress(slurm_exec *x, int i, const slurm_job_entry *e);
void slurm_exec_scancel(const sslot *s, const char *id, const char *why);
void slurm_exec_cancel_duplicates(sslot *s, const slurm_listing *L);
void slurm_exec_submit(slurm_exec *x, int i);
void slurm_exec_adopt_or_submit(slurm_exec *x, int i, const slurm_listing *L, bool cancel);
void slurm_exec_judge_end(slurm_exec *x, int i, const slurm_listing *L, const slurm_job_entry *e, bool cancel);

/* executor_slurm.c */
void slurm_exec_forget_add(slurm_exec *x, const forget_entry *from, const char *job_id, const char *dir, bool now);

/* The time limit of one Slurm job, minutes: --slurm-time, or "auto": 1.5
 * times the wall time of work particle-steps at the rate measured on the
 * server's finished jobs (measured_rate, particle-steps per wall second of
 * one job: jobs_measured_rate, the campaign cost model's calibration) once
 * measured_on >= SLURM_CALIBRATE_MIN of them have finished, before that at
 * the fixed --slurm-rate x --slurm-cpus; plus the signal margin twice and 5
 * minutes; at least SLURM_MIN_LIMIT_MIN, at most --slurm-time-max (also
 * for work < 0: unknown).  why: a line saying which rate it used.  A run
 * longer than its limit is no failure: it checkpoints and requeues itself,
 * window after window.  (Pure: tests/slurm/test_slurm_cmd.c.) */
int slurm_time_limit(const executor_config *cfg, double work, double measured_rate, size_t measured_on, char *why,
                     size_t cap);

#endif /* DAEMON_SLURM_EXEC_H */
