/*
 * executor.h -- where the server's jobs run: `--executor local` (worker
 * threads of this process, workers.h; the default) or `--executor slurm`
 * (one Slurm batch job per job, executor_slurm.c).  The event loop talks to
 * either through this one interface, by slot: it hands a job to an idle
 * slot, sends commands, copies progress, and learns the end of every job
 * from exactly one EV_WORKER_END in its mailbox (events.h) -- the contract
 * of workers.h, which the local executor is.
 *
 *   slots       local: --workers threads.  slurm: --slurm-max-jobs jobs
 *               handed to Slurm at once (Slurm decides when each runs).
 *   start       local: the worker builds or resumes the job.  slurm: adopts
 *               the job's Slurm job if one is alive (found by the id
 *               recorded in the job folder, or by its comment), else
 *               submits it with sbatch.
 *   cancel      local: the worker stops.  slurm: scancel; the end event
 *               comes once Slurm says the job has ended.
 *   stop        (daemon shutdown) local: checkpoint, then end as
 *               WORKER_STOPPED.  slurm: the job stays on Slurm and the slot
 *               ends as WORKER_STOPPED at once; the next daemon re-adopts it.
 *   checkpoint  (SIGUSR1) local: checkpoint now.  slurm: nothing (runs on
 *               Slurm checkpoint on their own cadence and before each time
 *               limit).
 *   progress    local: the worker's snapshot.  slurm: Slurm's state of the
 *               job and the run's own DIR/progress.json.
 *   forget      a job the server will not run again (cancelled while queued
 *               or while the daemon was down): slurm cancels a Slurm job of
 *               it still alive; local has nothing to do.
 */
#ifndef DAEMON_EXECUTOR_H
#define DAEMON_EXECUTOR_H

#include <stdbool.h>
#include <stddef.h>

#include "events.h"
#include "store.h"
#include "workers.h"

/* The options of both executors (dustdemd serve --help lists them). */
typedef struct executor_config {
    char kind[16];               /* "local" or "slurm" */
    char partition[128];         /* slurm: --partition ("" none) */
    char account[128];           /* slurm: --account ("" none) */
    char time[32];               /* slurm: "auto" (cost model, capped) or minutes */
    int time_max;                /* slurm: cap of "auto", minutes */
    int cpus;                    /* slurm: --cpus-per-task, also the run's --threads */
    char sbatch_args[1024];      /* slurm: more sbatch arguments, split at blanks */
    char dustdemd[STORE_PATH_MAX]; /* slurm: dustdemd on the nodes ("" this program) */
    int max_jobs;                /* slurm: jobs handed to Slurm at once */
    double poll;                 /* slurm: seconds between looks at squeue */
    int retries;                 /* slurm: unexpected ends without progress before a job fails */
    double signal_margin;        /* slurm: USR1 this many seconds before the time limit */
    double rate;                 /* slurm: particle-steps per second per CPU, for "auto" */
} executor_config;

typedef struct executor executor;

/* Checks the options of cfg->kind (a usage error: -1 with a message naming
 * the option). */
int executor_config_check(const executor_config *cfg, char *err, size_t errlen);

/* n_workers: slots of the local executor.  state_dir: the server's state
 * directory (its jobs are state_dir/jobs/<id>).  NULL with err when the
 * executor cannot run (slurm: Slurm not reachable, a state directory
 * Slurm cannot use). */
executor *executor_new(const executor_config *cfg, int n_workers, const char *state_dir, events *ev, char *err,
                       size_t errlen);

/* Stops the executor (the loop has ended every job first: see workers.h). */
void executor_destroy(executor **x);

const char *executor_kind(const executor *x);

/* One line for the start-up log: "3 workers", "slurm: partition debug, ...". */
void executor_describe(const executor *x, char *buf, size_t cap);

int executor_count(const executor *x);
int executor_start(executor *x, int slot, const worker_job *j, char *err, size_t errlen);
void executor_cancel(executor *x, int slot);
void executor_stop(executor *x, int slot);
void executor_checkpoint(executor *x, int slot);
bool executor_progress(executor *x, int slot, job_progress *out);
void executor_forget(executor *x, const char *job, const char *dir);

#endif /* DAEMON_EXECUTOR_H */
