/*
 * workers.h -- the worker threads of `dustdemd serve`: each runs one job at
 * a time, from its scene or from its newest valid checkpoint, to its result.
 *
 * A worker owns its job's folder while the job runs: it writes the
 * checkpoints (daemon/checkpoint.h) and result.json there and appends to
 * job.log; the event loop writes status.json (through the store thread).
 * It never touches the loop's state: it publishes a progress snapshot
 * (job_progress, copied under the slot's mutex by workers_progress) after
 * every chunk of steps, and posts EV_CHECKPOINT and, at the end, exactly one
 * EV_WORKER_END to the loop's mailbox.  The loop commands it through flags
 * that the worker reads between chunks: cancel, stop (checkpoint, then
 * end as WORKER_STOPPED: a daemon shutdown) and checkpoint-now (SIGUSR1).
 *
 * Chunks are sized to about WORKERS_CHUNK_S of wall time, so a command
 * takes effect within about that long; the engine's trajectory does not
 * depend on the slicing (core/job/job.c), so neither does the result.
 *
 * Checkpoint cadence: the scene's own `checkpoint` options when it sets
 * them (every_steps, every_seconds, keep), otherwise the daemon's defaults.
 * End: the final state as the disk policy says (final.h: a snapshot, a
 * checkpoint, or both), then result.json, then the checkpoints the policy
 * does not keep are removed.
 *
 * Resume: the checkpoints of the folder, newest first; the first that
 * passes every check of ckpt_read, belongs to this job's scene and imports
 * into the engine is continued (bit for bit the run that would have
 * happened); a file that fails is reported and set aside (renamed, never
 * deleted); with none left the job restarts from its scene, which gives
 * the same result too (runs are deterministic), only later.
 */
#ifndef DAEMON_WORKERS_H
#define DAEMON_WORKERS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"
#include "events.h"
#include "final.h"
#include "scene.h"
#include "store.h"

#define WORKERS_CHUNK_S 0.1

typedef struct worker_job {
    char job[PROTO_JOB_ID_MAX + 1];
    char dir[STORE_PATH_MAX];     /* the job's folder */
    dust_scene scene;             /* as submitted (resolved by the engine) */
    proto_run_options run;        /* the scene's run options */
    int threads;                  /* OpenMP threads; 0: 1 below 10,000 particles, else the online CPUs */
    bool resume;                  /* look for a checkpoint first */
    double checkpoint_every_s;    /* default cadence, wall s (0: none) */
    int checkpoint_keep;          /* default number of checkpoints kept */
    double wall_before;           /* wall seconds of earlier sessions */
    final_policy keep_finished;   /* what a finished job keeps (final.h) */
    int64_t max_particles;        /* the built scene's N may not exceed it (max-particles; 0: no limit) */
    double measured_rate;         /* particle-steps per wall s of the server's finished jobs (NaN: none) */
    size_t measured_on;           /* how many finished jobs it was measured on (jobs_measured_rate) */
} worker_job;

typedef struct workers workers;

workers *workers_new(int n, events *ev, char *err, size_t errlen);

/* Tells every worker to quit once idle and joins them (the loop first stops
 * the running jobs and waits for their EV_WORKER_END). */
void workers_destroy(workers **w);

int workers_count(const workers *w);

/* Hands j to the idle worker `slot`.  -1 (err) when out of memory. */
int workers_start(workers *w, int slot, const worker_job *j, char *err, size_t errlen);

void workers_cancel(workers *w, int slot);
void workers_stop(workers *w, int slot);
void workers_checkpoint(workers *w, int slot);

/* The latest snapshot of slot's job (false when the slot is idle). */
bool workers_progress(workers *w, int slot, job_progress *out);

/* A progress record with every field unknown. */
void workers_progress_init(job_progress *p);

#endif /* DAEMON_WORKERS_H */
