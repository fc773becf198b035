/*
 * progress_file.h -- DIR/progress.json: what a run reports about itself, for
 * whoever watches its folder without talking to it (the Slurm executor of
 * `dustdemd serve`, people looking at an array job's folders).
 *
 * `dustdemd run` writes it (atomically, files_write_atomic) while it holds
 * the folder's lock: when the job is built, every --progress-every seconds
 * (10 by default), after each checkpoint, and once more when it ends --
 * state done, stopped (exit 4: checkpointed, continue later) or failed,
 * with its exit status and the last thing it said (why it failed, or the
 * outcome).  It is the run's file, never the server's: the server's own
 * record of a job is status.json (a status reply), written only by the
 * server.
 *
 * A run inside a Slurm job also records $SLURM_JOB_ID and
 * $SLURM_RESTART_COUNT, so that a reader can tell which attempt of a job
 * wrote the file (an older attempt's "failed" is not the current one's).
 *
 * One object, keys in the table of progress_file.c (also listed in
 * docs/checkpoint.md):
 *   {"state": "running", "exit_status": null, "message": "...",
 *    "n_particles": 800, "step": 1200, "max_steps": 40000, "time": 1.2e-8,
 *    "max_time": 4e-7, "contacts": 1500, "n_largest": 800,
 *    "steps_per_s": 2100.5, "eta_s": 18.4, "decidable_step": 9000,
 *    "decidable_time": 9e-8, "eta_decidable_s": 3.7, "checkpoint_step": 1000,
 *    "checkpoint_time": 1797000000.1, "resumed_step": null,
 *    "wall_seconds": 12.5, "updated": 1797000003.2, "pid": 4242,
 *    "host": "node7", "slurm_job_id": "123", "slurm_restarts": 1}
 * Unknown numbers are null; SI units; times of day are Unix seconds.
 * decidable_step/decidable_time: the earliest the stopping rule can decide
 * (null when the run does not stop once decided); eta_decidable_s: wall
 * seconds to it, null once passed.  A file without these keys (an older
 * dustdemd) reads as null.
 */
#ifndef DAEMON_PROGRESS_FILE_H
#define DAEMON_PROGRESS_FILE_H

#include <stddef.h>
#include <stdint.h>

#define PROGRESS_FILE_NAME "progress.json"
#define PROGRESS_MESSAGE_MAX 480
#define PROGRESS_FILE_MAX_BYTES (64u << 10)

typedef enum progress_state {
    PROGRESS_RUNNING = 0,
    PROGRESS_STOPPED, /* checkpointed and stopped (exit 4): continues in a later process */
    PROGRESS_DONE,    /* result.json written (exit 0) */
    PROGRESS_FAILED,  /* ended without a result (exit 1, 2 or 3) */
    PROGRESS_N_STATES
} progress_state;

typedef struct progress_record {
    progress_state state;
    int exit_status;                         /* -1 while running */
    char message[PROGRESS_MESSAGE_MAX + 1];  /* "" when there is nothing to say */
    int64_t n_particles, step, max_steps, contacts, n_largest; /* -1: unknown */
    double time, max_time;                   /* simulated, s */
    double steps_per_s, eta_s;               /* NaN: unknown */
    int64_t decidable_step;                  /* earliest step the rule can decide at, when the run
                                                stops once decided (progress_decidable_step); -1 none */
    double decidable_time;                   /* its simulated time, s; NaN none */
    double eta_decidable_s;                  /* wall s to decidable_step; NaN unknown or passed */
    int64_t checkpoint_step;                 /* newest checkpoint of this run; -1 none */
    double checkpoint_time;                  /* Unix s it was written; NaN none */
    int64_t resumed_step;                    /* step this process resumed from; -1 started from the scene */
    double wall_seconds;                     /* every process of the run, s */
    double updated;                          /* Unix s when written */
    int64_t pid;
    char host[64];
    char slurm_job_id[32];                   /* $SLURM_JOB_ID, "" outside Slurm */
    int64_t slurm_restarts;                  /* $SLURM_RESTART_COUNT, 0 when unset */
} progress_record;

/* A record with every number unknown, state running, and pid, host and the
 * Slurm variables of this process filled in. */
void progress_record_init(progress_record *r);

/* "running", "stopped", "done", "failed". */
const char *progress_state_name(progress_state s);

/* Writes r (with updated = now) to dir/progress.json atomically.  0 or -1
 * with err. */
int progress_file_write(const char *dir, progress_record *r, char *err, size_t errlen);

/* Reads dir/progress.json.  0, or -1 with err (missing, unreadable, or not
 * a progress record: a key of the wrong type, a state that does not
 * exist). */
int progress_file_read(const char *dir, progress_record *r, char *err, size_t errlen);

#endif /* DAEMON_PROGRESS_FILE_H */
