/*
 * store.h -- the daemon's disk writer: one background thread that creates
 * job folders, replaces status files, reads results and archives purged
 * jobs, so that the event loop never waits on the disk.
 *
 * The loop fills a store_task, pushes it, and goes on serving; the store
 * thread posts each finished task back as an EV_STORE event, whose handler
 * in the loop sends the replies that waited for it.
 *
 * Two lanes.  store_push queues a task on the main lane, store_push_bulk on
 * the bulk lane (the job folders of a campaign: thousands at once).  The
 * thread takes the main lane first, whole, and a group of at most
 * STORE_BULK_GROUP bulk tasks only when the main lane is empty, so a cancel,
 * a submit or a status write waits for one bulk group at most, never for a
 * whole campaign.  Within a lane tasks run in the order pushed; a bulk task
 * runs after every main-lane task pushed before it (campaign.json before
 * the campaign's jobs).  A task for a job whose folder is still in the bulk
 * lane must follow that folder: store_promote moves it to the main lane
 * first (serve_write_status, on_jobs.c, does so before any other task of such a job).
 *
 * Group commit.  The thread runs the tasks it took as one group: every file
 * is written to a temporary file in its folder, the temporary files are
 * fsynced together (from several threads, so that the file system commits
 * them in one journal transaction rather than one each), renamed into
 * place, and then every folder that changed is fsynced once (also the
 * parent of each new folder: STATE/jobs, STATE/archive, STATE/campaigns).
 * Only then are the group's events posted: a reply that waited for a task
 * is sent once its files and their directory entries are on disk, so an
 * acknowledged job survives a crash of the daemon or of the machine.  A
 * task that fails (write, fsync, rename) fails alone; a failed folder
 * fsync fails the tasks that wrote into it.  Two tasks of one group never
 * write the same file (the group ends before such a task).
 *
 * Test hook: DUSTDEM_STORE_HOLD=bulk:K (K >= 1) holds the bulk lane before
 * its K-th group: the thread writes STATE/hold.store-bulk-K and takes no
 * bulk task until a test removes that file, while the main lane goes on.
 * Unset in production; store_hold_check refuses a bad value.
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
#define STORE_BULK_GROUP 128 /* bulk tasks per group */
#define STORE_MAIN_GROUP 512 /* main-lane tasks per group */

typedef enum store_op {
    STORE_CREATE_JOB = 0, /* mkdir dir; write scene.json, then status.json; on failure remove them */
    STORE_WRITE_STATUS,   /* replace status.json */
    STORE_READ_RESULT,    /* read result.json into result_json, and its summary (n_largest, f_gro, outcome) */
    STORE_WRITE_FILE,     /* mkdir -p dir; replace dir/file_name with data (campaign files) */
    STORE_ARCHIVE_JOB     /* a purged job: rename dir to archive_dir (a free name); keep only its small files */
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
    char *archive_dir;                   /* ARCHIVE: STATE/archive/<id> (".N" appended when taken), owned */
    int bulk;                            /* queued on the bulk lane (store.c's) */
    int rc;            /* 0 ok, -1 failed (err says why) */
    char err[512];
    void *waiters;     /* the loop's replies waiting for this task (opaque here) */
    struct store_task *next, *prev; /* the store's lane (prev: the bulk lane only) */
} store_task;

typedef struct store store;

/* Checks DUSTDEM_STORE_HOLD: 0 when unset or valid, else -1 with err. */
int store_hold_check(char *err, size_t errlen);

/* Starts the thread; state_dir is where a DUSTDEM_STORE_HOLD file goes. */
store *store_new(events *ev, const char *state_dir, char *err, size_t errlen);

/* Finishes every pushed task, then stops the thread and frees the store. */
void store_destroy(store **s);

/* Queues t on the main lane (ownership passes to the store until its
 * EV_STORE event). */
void store_push(store *s, store_task *t);

/* Queues t on the bulk lane (campaign job folders). */
void store_push_bulk(store *s, store_task *t);

/* If t (pushed, its event not yet handled) still waits in the bulk lane,
 * moves it to the end of the main lane, so that a main-lane task pushed
 * next runs after it.  Otherwise nothing: it has run or runs in the
 * current group, before any task pushed from now on. */
void store_promote(store *s, store_task *t);

/* How many pushed tasks the thread has not finished yet. */
size_t store_pending(store *s);

store_task *store_task_new(store_op op, const char *dir, const char *job);
void store_task_free(store_task *t);

#endif /* DAEMON_STORE_H */
