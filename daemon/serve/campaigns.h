/*
 * campaigns.h -- the campaigns of `dustdemd serve`: a study submitted as
 * one object (proto/campaign.h) whose runs are ordinary jobs of the job
 * table (jobs.h), kept in the state directory, recovered on restart, and
 * reported on with a cost model of this server.  Owned by the event loop
 * alone, like the job table.
 *
 * State directory: STATE/campaigns/<id>/
 *   campaign.json  the campaign document, canonical text (re-parsed on
 *                  start; the runs' scenes and ids follow from it)
 *   state.json     {"submitted": Unix s, "priority": p, "cancelled": bool}
 * both replaced atomically through the store thread.  The jobs live in
 * STATE/jobs/<run-id>/ as every job does.
 *
 * Life: campaign_submit writes campaign.json and state.json, then creates
 * one job per run (the campaign's priority, its submission time, name
 * "<campaign> p<point> r<k>"), and answers once the two files are on disk;
 * the job folders follow on the store's bulk lane (store.h), in group
 * commits behind every other write, so the server keeps answering.  A
 * repeated submit of the same document answers with the same campaign and
 * creates only jobs that are missing (none, normally); another document
 * under the same name is a conflict.  On start (campaigns_load, after
 * jobs_load) every campaign folder is read back and its runs are tied to
 * their jobs again; jobs still missing (a crash between campaign.json and
 * the last job folder) are created by the loop.  Cancel cancels every
 * queued or running job of the campaign and records it in state.json.
 *
 * Order: each run's job carries round = k and cost = the predicted work
 * N x steps (N from the resolved scene, steps = ceil(max_time / dt)), so
 * jobs_next runs round 1 of every point before round 2 of any, cheapest
 * point first.
 *
 * The cost model: the wall time of a run is k x N x steps.  k is calibrated
 * on the jobs already done on this server (sum of their wall_seconds over
 * the sum of N x steps), steps of an unfinished run predicted as
 * max_steps x the mean fraction steps / max_steps of the campaign's done
 * runs (of every done job while the campaign has none; 1 before any).  The
 * campaign's ETA is the predicted wall time of the work left divided over
 * the workers, or the longest single run left if that is longer.
 */
#ifndef DAEMON_CAMPAIGNS_H
#define DAEMON_CAMPAIGNS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "campaign.h"
#include "jobs.h"
#include "messages.h"
#include "store.h"

/* What the status shows of a finished run, read once from its result.json. */
typedef struct campaign_result {
    bool known;
    int64_t n_largest;
    double f_gro;
    char outcome[PROTO_OUTCOME_MAX + 1];
} campaign_result;

typedef struct campaign {
    proto_campaign *def;
    char dir[STORE_PATH_MAX];  /* STATE/campaigns/<id> */
    double submitted;          /* Unix s */
    int64_t priority;
    bool cancelled;
    bool stored;               /* campaign.json and state.json were written (or read back) */
    size_t pending;            /* store tasks of its creation (or cancel) in flight */
    char error[PROTO_TEXT_MAX + 1]; /* the first of them that failed; "" none */
    void *waiters;             /* replies waiting for those tasks (on_campaigns.c's) */
    job **jobs;                /* per run: its job, NULL while it has none */
    campaign_result *results;  /* per run */
    int64_t *n_est, *steps_est; /* per run: particles and max_steps from the resolved scene */
    size_t *create_order;      /* while its jobs are being created (ensure_jobs, on_campaigns.c, a chunk per loop
                                * turn): the runs in order, NULL otherwise */
    size_t create_at, create_made; /* the next index into create_order; jobs made in this pass */
} campaign;

typedef struct campaigns {
    campaign **v;              /* in submission order */
    size_t n, cap;
    char root[STORE_PATH_MAX - PROTO_JOB_ID_MAX - 2]; /* STATE/campaigns */
} campaigns;

/* Creates STATE/campaigns if needed.  0 or -1 with err. */
int campaigns_init(campaigns *cs, const char *state_dir, char *err, size_t errlen);
void campaigns_free(campaigns *cs);

campaign *campaigns_find(const campaigns *cs, const char *id);

/* A new campaign (taking def), appended; NULL when out of memory (def is
 * then destroyed). */
campaign *campaigns_add(campaigns *cs, proto_campaign *def, double submitted, int64_t priority);

/* Removes (and frees) a campaign, untying its jobs. */
void campaigns_remove(campaigns *cs, campaign *c);

/* Ties run `run` of c to job j (and j's order fields to the run). */
void campaigns_tie(campaign *c, size_t run, job *j);

/* The run indices of c in the order they are to run: by round (k), then
 * by predicted cost, then by index (malloc'd; NULL when out of memory). */
size_t *campaigns_order(const campaign *c);

/* Unties a job from its campaign (before jobs_remove). */
void campaigns_untie(job *j);

/* state.json of c (malloc'd), NULL when out of memory. */
char *campaigns_state_json(const campaign *c);

/* Loads every campaign folder and ties the runs to the jobs of js (see
 * above); problems with one folder are logged and it is skipped.  Returns
 * the number loaded. */
size_t campaigns_load(campaigns *cs, jobs *js);

/* The state of a run: its job's, or queued (cancelled for a cancelled
 * campaign) while it has none. */
proto_job_state campaigns_run_state(const campaign *c, size_t run);

/* The campaign's state: cancelled; done once every run has ended; running
 * while one runs; else queued. */
proto_job_state campaigns_state(const campaign *c);

/* One line of campaign_list. */
void campaigns_summary(const campaign *c, proto_campaign_summary *out);

/* Fills a campaign_status reply (runs, cost model, ETA) from the loop's
 * view of the jobs (refreshed by the caller) and the server's done jobs.
 * reply->runs is malloc'd; -1 when out of memory. */
int campaigns_status(const campaign *c, const jobs *js, int workers, proto_msg *reply);

#endif /* DAEMON_CAMPAIGNS_H */
