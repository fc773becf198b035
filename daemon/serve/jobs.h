/*
 * jobs.h -- the job table of `dustdemd serve`: every job the daemon knows,
 * owned by the event loop alone, and its recovery from the state directory.
 *
 * State directory layout (STATE = --state):
 *   STATE/.dustdemd.lock      the single-instance lock (files_lock_dir)
 *   STATE/endpoint            the endpoint the daemon bound, one line
 *   STATE/jobs/<id>/          one folder per job (store.h lists its files)
 *
 * A job's life: submit creates it queued (in memory first, then its folder
 * through the store; it is scheduled only once the folder is on disk);
 * the scheduler hands the queued job with the highest priority, then the
 * earliest submission, to an idle worker (running) -- the runs of one
 * campaign, submitted together, go round by round (run 1 of every point
 * before run 2 of any), the cheapest point first within a round; the worker's end event
 * makes it done, failed, cancelled, or queued again (a shutdown).  Each
 * change of state is written to status.json.
 *
 * Retention (--retain-finished-count/-seconds, cron.c): a finished job
 * (done, failed, cancelled) beyond the limit is purged: taken out of the
 * table, and its folder moved to STATE/archive/<id>/ by the store
 * (store.h), where a restart no longer finds it.
 *
 * Look-ups by id go through a hash index (open addressing, linear probing,
 * FNV-1a of the id), so that a campaign submit of R runs into a table of N
 * jobs costs R look-ups, not R x N comparisons.
 *
 * Recovery (jobs_load, at start, before the socket is bound): every folder
 * of STATE/jobs whose name is a valid id and holds a readable scene.json is
 * a job.  status.json gives its state (a missing or unreadable one counts
 * as queued).  done, failed and cancelled stay as they were (a done job
 * whose result.json is gone is run again); queued and running jobs are
 * queued with resume set (the worker continues from the newest valid
 * checkpoint); a queued or running job whose result.json exists finished
 * just before a crash and is done.
 */
#ifndef DAEMON_JOBS_H
#define DAEMON_JOBS_H

#include <stdbool.h>
#include <stddef.h>

#include "dust.h"
#include "messages.h"
#include "scene.h"
#include "store.h"

typedef struct job {
    proto_job_status st;        /* what status reports (the loop's copy) */
    dust_scene scene;           /* as submitted */
    char *scene_json;           /* exact text, as in scene.json */
    proto_run_options run;      /* the scene's run options */
    char dir[STORE_PATH_MAX];   /* STATE/jobs/<id> */
    int slot;                   /* worker running it, -1 none */
    bool persisted;             /* its folder is on disk */
    bool resume;                /* look for checkpoints when it starts */
    store_task *creating;       /* the create task in flight, NULL once done */
    /* campaign jobs (campaigns.h); a plain job has campaign NULL and the rest 0 */
    struct campaign *campaign;  /* the campaign it is a run of */
    size_t run_index;           /* index of that run in the campaign */
    unsigned round;             /* the run's index k: round k of a campaign runs before round k + 1 */
    double cost;                /* predicted work, particles x steps: cheapest first within a round */
    unsigned tasks;             /* store tasks for it in flight (on_jobs.c): it is not purged meanwhile */
    bool doomed;                /* marked for jobs_remove_marked */
} job;

typedef struct jobs {
    job **v;                    /* in submission order */
    size_t n, cap;
    job **idx;                  /* hash index by id: NULL free, JOBS_GONE a removed entry */
    size_t idx_cap, idx_used;   /* slots (a power of two), slots not free (live + removed) */
    char root[STORE_PATH_MAX - PROTO_JOB_ID_MAX - 2]; /* STATE/jobs (so that root/<id> fits) */
} jobs;

/* Creates STATE/jobs if needed.  0 or -1 with err. */
int jobs_init(jobs *js, const char *state_dir, char *err, size_t errlen);
void jobs_free(jobs *js);

/* The job with this id, or NULL (the index: constant time). */
job *jobs_find(const jobs *js, const char *id);

/* A new queued job with this id (not yet persisted), appended; NULL when
 * out of memory (then scene_json stays the caller's).  Takes ownership of
 * scene_json.  The id must not be in the table yet. */
job *jobs_add(jobs *js, const char *id, const dust_scene *scene, char *scene_json, const proto_run_options *run);

/* Removes and frees j (the order of the others is kept). */
void jobs_remove(jobs *js, job *j);

/* Removes and frees every job with doomed set, in one pass; returns how
 * many. */
size_t jobs_remove_marked(jobs *js);

/* Whether a runs before b: higher priority, then earlier submission, then
 * the lower round, then the lower cost (ties: the table's order). */
bool jobs_before(const job *a, const job *b);

/* The job to run next, or NULL: the order above. */
job *jobs_next(const jobs *js);

size_t jobs_count(const jobs *js, proto_job_state state);

/* Whether a job counts for the cost model: done, with its particles, steps,
 * max_steps and wall seconds known. */
bool jobs_cost_usable(const job *j);

/* The rate of the jobs done on this server, particle-steps per wall second
 * of one job: the sum of their N x steps over the sum of their wall seconds
 * (the inverse of the campaign cost model's k, campaigns.h); NaN when none.
 * *n: how many jobs it was measured on. */
double jobs_measured_rate(const jobs *js, size_t *n);

/* status.json text for j (a status reply holding this one job); NULL with
 * err on failure. */
char *jobs_status_json(const job *j, char *err, size_t errlen);

/* Loads every job of the state directory (see above); problems with one
 * folder are logged and the folder skipped.  Returns the number loaded. */
size_t jobs_load(jobs *js);

/* cap - 1 characters of [a-z0-9] from the kernel's random source (time and
 * a counter where there is none: unique enough here), NUL-terminated; for
 * job ids and the Slurm executor's instance token. */
void jobs_random_token(char *out, size_t cap);

/* Particles of a scene, estimated before building it (N = phi (R/r1)^3 per
 * aggregate, docs/model.md §14; 2 for a pair). */
double jobs_estimate_particles(const dust_scene *sc);

#endif /* DAEMON_JOBS_H */
