/*
 * store.c -- the disk-writer thread (store.h).
 *
 * Layout: task helpers, the three operations (a result is checked to be one
 * JSON object before it is handed to the loop), the thread (a FIFO under a
 * mutex and a condition variable), new/destroy/push.
 */
#define _POSIX_C_SOURCE 200809L

#include "store.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "files.h"
#include "log.h"

struct store {
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    store_task *head, *tail;
    size_t pending;
    bool quit;
    events *ev;
};

store_task *store_task_new(store_op op, const char *dir, const char *job)
{
    store_task *t = calloc(1, sizeof *t);
    if (t == NULL)
        return NULL;
    t->op = op;
    snprintf(t->dir, sizeof t->dir, "%s", dir);
    snprintf(t->job, sizeof t->job, "%s", job);
    return t;
}

void store_task_free(store_task *t)
{
    if (t == NULL)
        return;
    free(t->scene_json);
    free(t->status_json);
    free(t->log_line);
    free(t->result_json);
    free(t->diagnostics_csv);
    free(t->data);
    free(t);
}

static void remove_file(const char *dir, const char *name)
{
    char path[STORE_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    unlink(path);
}

static int create_job(store_task *t)
{
    if (mkdir(t->dir, 0755) != 0 && errno != EEXIST) {
        snprintf(t->err, sizeof t->err, "cannot create %.400s: %s", t->dir, strerror(errno));
        return -1;
    }
    const char *scene = t->scene_json != NULL ? t->scene_json : "";
    const char *status = t->status_json != NULL ? t->status_json : "";
    if (files_write_atomic(t->dir, "scene.json", scene, strlen(scene), t->err, sizeof t->err) != 0 ||
        files_write_atomic(t->dir, "status.json", status, strlen(status), t->err, sizeof t->err) != 0) {
        /* Leave no half-made job behind: a restart would find it. */
        remove_file(t->dir, "status.json");
        remove_file(t->dir, "scene.json");
        remove_file(t->dir, "job.log");
        rmdir(t->dir);
        return -1;
    }
    return 0;
}

static int write_status(store_task *t)
{
    const char *status = t->status_json != NULL ? t->status_json : "";
    return files_write_atomic(t->dir, "status.json", status, strlen(status), t->err, sizeof t->err);
}

/* Reads result.json and checks that it is one JSON object, since the reply
 * carries it verbatim: a damaged file must become an error reply, not a
 * malformed one. */
static int read_result(store_task *t)
{
    char path[STORE_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/result.json", t->dir);
    size_t len;
    if (files_read_all(path, STORE_RESULT_MAX, &t->result_json, &len, t->err, sizeof t->err) != 0)
        return -1;
    const char *end = NULL;
    cJSON *doc = cJSON_ParseWithLengthOpts(t->result_json, len, &end, 0);
    bool ok = cJSON_IsObject(doc);
    for (size_t at = end != NULL ? (size_t)(end - t->result_json) : len; ok && at < len; at++)
        ok = t->result_json[at] == ' ' || t->result_json[at] == '\n' || t->result_json[at] == '\r' ||
             t->result_json[at] == '\t';
    if (ok) {
        const cJSON *nl = cJSON_GetObjectItemCaseSensitive(doc, "n_largest");
        const cJSON *fg = cJSON_GetObjectItemCaseSensitive(doc, "f_gro");
        const cJSON *oc = cJSON_GetObjectItemCaseSensitive(doc, "outcome");
        ok = cJSON_IsNumber(nl) && nl->valuedouble >= 0 && nl->valuedouble <= 9007199254740991.0 &&
             (cJSON_IsNumber(fg) || cJSON_IsNull(fg)) && cJSON_IsString(oc) &&
             strlen(oc->valuestring) < sizeof t->summary.outcome;
        if (ok) {
            t->summary.n_largest = (int64_t)nl->valuedouble;
            t->summary.f_gro = cJSON_IsNumber(fg) ? fg->valuedouble : NAN;
            snprintf(t->summary.outcome, sizeof t->summary.outcome, "%s", oc->valuestring);
        }
    }
    cJSON_Delete(doc);
    if (!ok) {
        snprintf(t->err, sizeof t->err,
                 "result.json of job %s is damaged (not one JSON object with n_largest, f_gro and outcome)", t->job);
        free(t->result_json);
        t->result_json = NULL;
        return -1;
    }
    if (t->want_diagnostics) {
        /* optional: a job without diagnostics has no file */
        snprintf(path, sizeof path, "%s/diagnostics.csv", t->dir);
        size_t dlen;
        char derr[256];
        if (files_read_all(path, PROTO_DIAGNOSTICS_MAX, &t->diagnostics_csv, &dlen, derr, sizeof derr) != 0) {
            t->diagnostics_csv = NULL;
        } else if (memchr(t->diagnostics_csv, '\0', dlen) != NULL) {
            free(t->diagnostics_csv);
            t->diagnostics_csv = NULL;
        }
    }
    return 0;
}

static int write_file(store_task *t)
{
    const char *data = t->data != NULL ? t->data : "";
    if (files_mkdir_p(t->dir, t->err, sizeof t->err) != 0)
        return -1;
    return files_write_atomic(t->dir, t->file_name, data, strlen(data), t->err, sizeof t->err);
}

static void run_task(store_task *t)
{
    switch (t->op) {
    case STORE_CREATE_JOB:
        t->rc = create_job(t);
        break;
    case STORE_WRITE_STATUS:
        t->rc = write_status(t);
        break;
    case STORE_READ_RESULT:
        t->rc = read_result(t);
        break;
    case STORE_WRITE_FILE:
        t->rc = write_file(t);
        break;
    }
    if (t->rc == 0 && t->log_line != NULL && t->op != STORE_WRITE_FILE)
        log_job_only(t->dir, "%s", t->log_line);
    if (t->rc != 0 && t->op != STORE_READ_RESULT)
        log_msg(LOG_LEVEL_ERROR, "job=%s store: %s", t->job, t->err);
}

static void *store_thread(void *arg)
{
    store *s = arg;
    pthread_mutex_lock(&s->lock);
    for (;;) {
        while (s->head == NULL && !s->quit)
            pthread_cond_wait(&s->cond, &s->lock);
        if (s->head == NULL && s->quit)
            break;
        store_task *t = s->head;
        s->head = t->next;
        if (s->head == NULL)
            s->tail = NULL;
        pthread_mutex_unlock(&s->lock);

        t->next = NULL;
        run_task(t);
        event *ev = events_alloc(EV_STORE);
        if (ev != NULL) {
            ev->task = t;
            events_push(s->ev, ev);
        } else {
            log_msg(LOG_LEVEL_ERROR, "job=%s store: out of memory reporting a finished task", t->job);
            store_task_free(t);
        }

        pthread_mutex_lock(&s->lock);
        s->pending--;
    }
    pthread_mutex_unlock(&s->lock);
    return NULL;
}

store *store_new(events *ev, char *err, size_t errlen)
{
    store *s = calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    s->ev = ev;
    pthread_mutex_init(&s->lock, NULL);
    pthread_cond_init(&s->cond, NULL);
    int rc = pthread_create(&s->thread, NULL, store_thread, s);
    if (rc != 0) {
        snprintf(err, errlen, "cannot start the store thread: %s", strerror(rc));
        pthread_cond_destroy(&s->cond);
        pthread_mutex_destroy(&s->lock);
        free(s);
        return NULL;
    }
    return s;
}

void store_destroy(store **sp)
{
    if (sp == NULL || *sp == NULL)
        return;
    store *s = *sp;
    pthread_mutex_lock(&s->lock);
    s->quit = true;
    pthread_cond_signal(&s->cond);
    pthread_mutex_unlock(&s->lock);
    pthread_join(s->thread, NULL);
    pthread_cond_destroy(&s->cond);
    pthread_mutex_destroy(&s->lock);
    free(s);
    *sp = NULL;
}

void store_push(store *s, store_task *t)
{
    t->next = NULL;
    pthread_mutex_lock(&s->lock);
    if (s->tail != NULL)
        s->tail->next = t;
    else
        s->head = t;
    s->tail = t;
    s->pending++;
    pthread_cond_signal(&s->cond);
    pthread_mutex_unlock(&s->lock);
}

size_t store_pending(store *s)
{
    pthread_mutex_lock(&s->lock);
    size_t n = s->pending;
    pthread_mutex_unlock(&s->lock);
    return n;
}
