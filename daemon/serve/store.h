/*
 * store.h -- the daemon's disk writer: one background thread that creates
 * job folders, replaces status files and reads results, so that the event
 * loop never waits on the disk.
 *
 * The loop fills a store_task, pushes it, and goes on serving; the store
 * thread runs tasks strictly in order (so two status writes of one job land
 * in the order they were made) and posts each finished task back as an
 * EV_STORE event, whose handler in the loop sends the replies that waited
 * for it.  Files are written with files_write_atomic (temporary file,
 * fsync, rename, fsync of the folder).
 *
 * Campaign folder (STATE/campaigns/<id>/, campaigns.h): campaign.json and
 * state.json, written with STORE_WRITE_FILE.
 *
 * Job folder (STATE/jobs/<id>/): scene.json (the scene as submitted, exact),
 * status.json (a status reply holding this one job), result.json (written
 * by the worker), checkpoint-*.h5 (the worker), job.log (log lines).
 */
#ifndef DAEMON_STORE_H
#define DAEMON_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "events.h"

#define STORE_PATH_MAX 4096
#define STORE_RESULT_MAX (64u << 20)

typedef enum store_op {
    STORE_CREATE_JOB = 0, /* mkdir dir; write scene.json, then status.json; on failure remove them */
    STORE_WRITE_STATUS,   /* replace status.json */
    STORE_READ_RESULT,    /* read result.json into result_json, and its summary (n_largest, f_gro, outcome) */
    STORE_WRITE_FILE      /* mkdir -p dir; replace dir/file_name with data (campaign files) */
} store_op;

typedef struct store_task {
    store_op op;
    char dir[STORE_PATH_MAX];
    char job[PROTO_JOB_ID_MAX + 1];
    char *scene_json;  /* CREATE: owned by the task */
    char *status_json; /* CREATE, WRITE_STATUS: owned by the task */
    char *log_line;    /* optional line for job.log, owned by the task */
    char *result_json; /* READ_RESULT: filled by the store thread, owned by the task */
    bool want_diagnostics; /* READ_RESULT: also read diagnostics.csv into diagnostics_csv */
    char *diagnostics_csv; /* READ_RESULT: NULL when the job has none; owned by the task */
    struct {           /* READ_RESULT: the numbers a campaign's status shows, when rc == 0 */
        int64_t n_largest;
        double f_gro;  /* NaN for pair scenes */
        char outcome[PROTO_OUTCOME_MAX + 1];
    } summary;
    char campaign[PROTO_JOB_ID_MAX + 1]; /* the campaign the task works for, "" none */
    char file_name[64];                  /* WRITE_FILE */
    char *data;                          /* WRITE_FILE: owned by the task */
    int rc;            /* 0 ok, -1 failed (err says why) */
    char err[512];
    void *waiters;     /* the loop's replies waiting for this task (opaque here) */
    struct store_task *next;
} store_task;

typedef struct store store;

store *store_new(events *ev, char *err, size_t errlen);

/* Finishes every pushed task, then stops the thread and frees the store. */
void store_destroy(store **s);

/* Queues t (ownership passes to the store until its EV_STORE event). */
void store_push(store *s, store_task *t);

/* How many pushed tasks the thread has not finished yet. */
size_t store_pending(store *s);

store_task *store_task_new(store_op op, const char *dir, const char *job);
void store_task_free(store_task *t);

#endif /* DAEMON_STORE_H */
