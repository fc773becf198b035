/*
 * store.c -- the disk-writer thread (store.h).
 *
 * Layout: task helpers; a group (store.h: write every file to a temporary
 * file, fsync them together, rename, fsync each changed folder once); the
 * result reader (a result is checked to be one JSON object before it is
 * handed to the loop) and the archive move; the thread (two FIFO lanes
 * under one mutex and condition variable, the test hold); new, destroy,
 * push, promote.
 */
#define _POSIX_C_SOURCE 200809L

#include "store.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "files.h"
#include "log.h"

#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

#define STORE_SYNC_THREADS 8         /* fsyncs in flight at once in a group */
#define STORE_HOLD_POLL_NS 20000000L /* 20 ms between looks at a hold file */

typedef struct lane {
    store_task *head, *tail;
} lane;

struct store {
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    lane main, bulk;
    size_t pending;
    bool quit;
    events *ev;
    char state_dir[STORE_PATH_MAX];
    long hold_group;      /* DUSTDEM_STORE_HOLD=bulk:K: K, 0 none */
    long bulk_groups;     /* bulk groups taken so far */
    bool hold_written;    /* the hold file was written (once) */
    bool hold_released;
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
    free(t->archive_dir);
    free(t);
}

static void remove_file(const char *dir, const char *name)
{
    char path[STORE_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    unlink(path);
}

/* The folder above dir ("" when it has none) into out. */
static void parent_of(const char *dir, char *out, size_t cap)
{
    snprintf(out, cap, "%s", dir);
    char *slash = strrchr(out, '/');
    if (slash == NULL)
        out[0] = '\0';
    else if (slash == out)
        out[1] = '\0';
    else
        *slash = '\0';
}

/* ------------------------------------------------------------ a group */

/* One file a group writes: to dir/.name.tmp, fsynced, renamed to dir/name. */
typedef struct gfile {
    size_t task;               /* index in the group */
    const char *dir, *name;
    const char *data;
    size_t len;
    int fd;                    /* the temporary file while it is open, -1 after */
    int rc;                    /* 0, or -1 with err */
    char err[256];
} gfile;

/* One folder a group fsyncs once, after the renames. */
typedef struct gdir {
    char path[STORE_PATH_MAX];
    int rc;
    char err[256];
} gdir;

#define TASK_DIRS 3 /* folders a task depends on: its own, its parent, the archive's parent */

typedef struct group {
    store_task **t;
    size_t n;
    gfile *files;
    size_t n_files;
    gdir *dirs;
    size_t n_dirs, cap_dirs;
    size_t (*deps)[TASK_DIRS]; /* per task: indices into dirs, SIZE_MAX none */
} group;

static size_t add_dir(group *g, const char *path)
{
    if (path[0] == '\0')
        return SIZE_MAX;
    for (size_t i = 0; i < g->n_dirs; i++)
        if (strcmp(g->dirs[i].path, path) == 0)
            return i;
    if (g->n_dirs == g->cap_dirs) {
        size_t cap = g->cap_dirs ? 2 * g->cap_dirs : 64;
        gdir *nd = realloc(g->dirs, cap * sizeof *nd);
        if (nd == NULL)
            return SIZE_MAX - 1; /* out of memory: the task fails */
        g->dirs = nd;
        g->cap_dirs = cap;
    }
    gdir *d = &g->dirs[g->n_dirs];
    snprintf(d->path, sizeof d->path, "%s", path);
    d->rc = 0;
    d->err[0] = '\0';
    return g->n_dirs++;
}

/* Notes that task k depends on folder path; -1 when out of memory. */
static int depend(group *g, size_t k, const char *path)
{
    size_t d = add_dir(g, path);
    if (d == SIZE_MAX - 1)
        return -1;
    for (int i = 0; i < TASK_DIRS; i++)
        if (g->deps[k][i] == SIZE_MAX || g->deps[k][i] == d) {
            g->deps[k][i] = d;
            return 0;
        }
    return 0;
}

static void add_file(group *g, size_t k, const char *dir, const char *name, const char *data)
{
    gfile *f = &g->files[g->n_files++];
    f->task = k;
    f->dir = dir;
    f->name = name;
    f->data = data != NULL ? data : "";
    f->len = strlen(f->data);
    f->fd = -1;
    f->rc = 0;
    f->err[0] = '\0';
}

static void tmp_path(const gfile *f, char *out, size_t cap)
{
    snprintf(out, cap, "%s/.%s.tmp", f->dir, f->name);
}

/* Runs fn(0 ... n-1) from up to STORE_SYNC_THREADS threads (fsyncs that the
 * file system then commits together); inline when threads cannot start. */
typedef struct pjob {
    void (*fn)(void *ctx, size_t i);
    void *ctx;
    size_t n;
    atomic_size_t next;
} pjob;

static void *pjob_thread(void *arg)
{
    pjob *p = arg;
    for (size_t i; (i = atomic_fetch_add(&p->next, 1)) < p->n;)
        p->fn(p->ctx, i);
    return NULL;
}

static void parallel(void (*fn)(void *ctx, size_t i), void *ctx, size_t n)
{
    pjob p = {fn, ctx, n, 0};
    atomic_init(&p.next, 0);
    pthread_t th[STORE_SYNC_THREADS];
    int started = 0;
    size_t want = n < 4 ? 0 : (n / 2 < STORE_SYNC_THREADS ? n / 2 : STORE_SYNC_THREADS);
    while ((size_t)started < want && pthread_create(&th[started], NULL, pjob_thread, &p) == 0)
        started++;
    pjob_thread(&p); /* this thread works too (and alone when none started) */
    for (int i = 0; i < started; i++)
        pthread_join(th[i], NULL);
}

static void sync_file(void *ctx, size_t i)
{
    gfile *f = &((gfile *)ctx)[i];
    if (f->fd < 0)
        return;
    if (fsync(f->fd) != 0 && f->rc == 0) {
        f->rc = -1;
        snprintf(f->err, sizeof f->err, "cannot fsync %.120s/.%.40s.tmp: %s", f->dir, f->name, strerror(errno));
    }
    if (close(f->fd) != 0 && f->rc == 0) {
        f->rc = -1;
        snprintf(f->err, sizeof f->err, "cannot close %.120s/.%.40s.tmp: %s", f->dir, f->name, strerror(errno));
    }
    f->fd = -1;
}

static void sync_dir(void *ctx, size_t i)
{
    gdir *d = &((gdir *)ctx)[i];
    d->rc = files_fsync_dir(d->path, d->err, sizeof d->err);
}

static void fail_task(store_task *t, const char *msg)
{
    if (t->rc == 0) {
        t->rc = -1;
        snprintf(t->err, sizeof t->err, "%s", msg);
    }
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

/* What an archived job keeps: its scene, last status, result and log. */
static bool archive_keeps(const char *name)
{
    return strcmp(name, "scene.json") == 0 || strcmp(name, "status.json") == 0 ||
           strcmp(name, "result.json") == 0 || strcmp(name, "job.log") == 0;
}

/* Removes everything below dir (and dir itself when self). */
static void remove_tree(const char *dir, bool self, bool keep_small)
{
    DIR *d = opendir(dir);
    if (d != NULL) {
        struct dirent *e;
        while ((e = readdir(d)) != NULL) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                continue;
            if (keep_small && archive_keeps(e->d_name))
                continue;
            char path[STORE_PATH_MAX + 256];
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            struct stat st;
            if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode))
                remove_tree(path, true, false);
            else
                unlink(path);
        }
        closedir(d);
    }
    if (self)
        rmdir(dir);
}

/* Moves the job folder to the archive (a free name: ID, else ID.1, ID.2, ...)
 * and drops its checkpoints and snapshots; the rename is the commit point,
 * made durable by the folder fsyncs of the group. */
static int archive_job(group *g, size_t k)
{
    store_task *t = g->t[k];
    char parent[STORE_PATH_MAX];
    if (t->archive_dir == NULL || strlen(t->archive_dir) + 16 > sizeof parent) {
        snprintf(t->err, sizeof t->err, "no archive folder given, or its path is too long");
        return -1;
    }
    parent_of(t->archive_dir, parent, sizeof parent);
    if (files_mkdir_p(parent, t->err, sizeof t->err) != 0)
        return -1;
    char target[STORE_PATH_MAX];
    snprintf(target, sizeof target, "%s", t->archive_dir);
    struct stat st;
    for (int n = 1; lstat(target, &st) == 0 && n < 1000000; n++)
        snprintf(target, sizeof target, "%.4000s.%d", t->archive_dir, n);
    if (rename(t->dir, target) != 0) {
        snprintf(t->err, sizeof t->err, "cannot move %.200s to %.200s: %s", t->dir, target, strerror(errno));
        return -1;
    }
    char *moved = strdup(target);
    if (moved != NULL) {
        free(t->archive_dir);
        t->archive_dir = moved;
    }
    remove_tree(target, false, true);
    char jobs_dir[STORE_PATH_MAX];
    parent_of(t->dir, jobs_dir, sizeof jobs_dir);
    if (depend(g, k, jobs_dir) != 0 || depend(g, k, parent) != 0 || depend(g, k, target) != 0) {
        snprintf(t->err, sizeof t->err, "out of memory");
        return -1;
    }
    return 0;
}

/* Phase A for one task: its folder, its temporary files (written, not yet
 * fsynced), or its whole work when it writes nothing (read, archive). */
static void prepare(group *g, size_t k)
{
    store_task *t = g->t[k];
    char parent[STORE_PATH_MAX];
    t->rc = 0;
    switch (t->op) {
    case STORE_CREATE_JOB:
        if (mkdir(t->dir, 0755) != 0 && errno != EEXIST) {
            snprintf(t->err, sizeof t->err, "cannot create %.400s: %s", t->dir, strerror(errno));
            t->rc = -1;
            return;
        }
        parent_of(t->dir, parent, sizeof parent);
        add_file(g, k, t->dir, "scene.json", t->scene_json);
        add_file(g, k, t->dir, "status.json", t->status_json);
        if (depend(g, k, t->dir) != 0 || depend(g, k, parent) != 0)
            fail_task(t, "out of memory");
        return;
    case STORE_WRITE_STATUS:
        add_file(g, k, t->dir, "status.json", t->status_json);
        if (depend(g, k, t->dir) != 0)
            fail_task(t, "out of memory");
        return;
    case STORE_WRITE_FILE:
        if (files_mkdir_p(t->dir, t->err, sizeof t->err) != 0) {
            t->rc = -1;
            return;
        }
        parent_of(t->dir, parent, sizeof parent);
        add_file(g, k, t->dir, t->file_name, t->data);
        if (depend(g, k, t->dir) != 0 || depend(g, k, parent) != 0)
            fail_task(t, "out of memory");
        return;
    case STORE_READ_RESULT:
        t->rc = read_result(t);
        return;
    case STORE_ARCHIVE_JOB:
        t->rc = archive_job(g, k);
        return;
    }
}

static void open_tmp(gfile *f)
{
    char tmp[STORE_PATH_MAX + 80];
    tmp_path(f, tmp, sizeof tmp);
    f->fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (f->fd < 0) {
        f->rc = -1;
        snprintf(f->err, sizeof f->err, "cannot create %.200s: %s", tmp, strerror(errno));
        return;
    }
    if (files_write_all(f->fd, f->data, f->len) != 0) {
        f->rc = -1;
        snprintf(f->err, sizeof f->err, "cannot write %.200s: %s", tmp, strerror(errno));
    }
}

/* Runs a group (store.h): every task's rc and err are set. */
static void run_group(group *g)
{
    for (size_t k = 0; k < g->n; k++) {
        for (int i = 0; i < TASK_DIRS; i++)
            g->deps[k][i] = SIZE_MAX;
        prepare(g, k);
    }
    /* temporary files: written, then fsynced together */
    for (size_t i = 0; i < g->n_files; i++)
        if (g->t[g->files[i].task]->rc == 0)
            open_tmp(&g->files[i]);
    parallel(sync_file, g->files, g->n_files);
    /* into place, in order */
    for (size_t i = 0; i < g->n_files; i++) {
        gfile *f = &g->files[i];
        store_task *t = g->t[f->task];
        char tmp[STORE_PATH_MAX + 80], final[STORE_PATH_MAX + 80];
        tmp_path(f, tmp, sizeof tmp);
        if (f->rc == 0 && t->rc == 0) {
            snprintf(final, sizeof final, "%s/%s", f->dir, f->name);
            if (rename(tmp, final) != 0) {
                f->rc = -1;
                snprintf(f->err, sizeof f->err, "cannot rename to %.200s: %s", final, strerror(errno));
            }
        }
        if (f->rc != 0 || t->rc != 0)
            unlink(tmp);
        if (f->rc != 0)
            fail_task(t, f->err);
    }
    /* every changed folder once */
    parallel(sync_dir, g->dirs, g->n_dirs);
    for (size_t k = 0; k < g->n; k++)
        for (int i = 0; i < TASK_DIRS; i++)
            if (g->deps[k][i] != SIZE_MAX && g->dirs[g->deps[k][i]].rc != 0)
                fail_task(g->t[k], g->dirs[g->deps[k][i]].err);
    for (size_t k = 0; k < g->n; k++) {
        store_task *t = g->t[k];
        if (t->rc != 0 && t->op == STORE_CREATE_JOB) {
            /* Leave no half-made job behind: a restart would find it. */
            remove_file(t->dir, "status.json");
            remove_file(t->dir, "scene.json");
            remove_file(t->dir, "job.log");
            rmdir(t->dir);
        }
        if (t->rc == 0 && t->log_line != NULL && t->op != STORE_WRITE_FILE && t->op != STORE_ARCHIVE_JOB)
            log_job_only(t->dir, "%s", t->log_line);
        if (t->rc != 0 && t->op != STORE_READ_RESULT)
            log_msg(LOG_LEVEL_ERROR, "job=%s store: %s", t->job, t->err);
    }
}

/* The files a task writes into its folder: 0, 1 or 2 names; an archive
 * (the whole folder) is "*". */
static int task_files(const store_task *t, const char *names[2])
{
    switch (t->op) {
    case STORE_CREATE_JOB:
        names[0] = "scene.json";
        names[1] = "status.json";
        return 2;
    case STORE_WRITE_STATUS:
        names[0] = "status.json";
        return 1;
    case STORE_WRITE_FILE:
        names[0] = t->file_name;
        return 1;
    case STORE_ARCHIVE_JOB:
        names[0] = "*";
        return 1;
    case STORE_READ_RESULT:
        break;
    }
    return 0;
}

/* Whether t touches a file one of the group's tasks writes. */
static bool clashes(store_task *const *v, size_t n, const store_task *t)
{
    const char *a[2];
    int na = task_files(t, a);
    if (na == 0)
        return false;
    for (size_t k = 0; k < n; k++) {
        const char *b[2];
        int nb = task_files(v[k], b);
        if (nb == 0 || strcmp(v[k]->dir, t->dir) != 0)
            continue;
        for (int i = 0; i < na; i++)
            for (int j = 0; j < nb; j++)
                if (strcmp(a[i], b[j]) == 0 || a[i][0] == '*' || b[j][0] == '*')
                    return true;
    }
    return false;
}

/* Takes up to max tasks from the head of l into v (ending before a clash). */
static size_t take(lane *l, store_task **v, size_t max)
{
    size_t n = 0;
    while (l->head != NULL && n < max && !clashes(v, n, l->head)) {
        store_task *t = l->head;
        l->head = t->next;
        if (l->head == NULL)
            l->tail = NULL;
        else
            l->head->prev = NULL;
        t->next = t->prev = NULL;
        t->bulk = false;
        v[n++] = t;
    }
    return n;
}

static void append(lane *l, store_task *t)
{
    t->next = NULL;
    t->prev = l->tail;
    if (l->tail != NULL)
        l->tail->next = t;
    else
        l->head = t;
    l->tail = t;
}

/* ------------------------------------------------------------ the thread */

int store_hold_check(char *err, size_t errlen)
{
    const char *v = getenv("DUSTDEM_STORE_HOLD");
    if (v == NULL || v[0] == '\0')
        return 0;
    char *end = NULL;
    long k = strncmp(v, "bulk:", 5) == 0 ? strtol(v + 5, &end, 10) : 0;
    if (end == NULL || end == v + 5 || *end != '\0' || k < 1 || k > 1000000000L) {
        snprintf(err, errlen, "DUSTDEM_STORE_HOLD must be bulk:K with K >= 1, got '%.100s'", v);
        return -1;
    }
    return 0;
}

/* Whether the bulk lane waits for the test hold now (called with the lock
 * held; writes the hold file once). */
static bool bulk_held(store *s)
{
    if (s->hold_group == 0 || s->hold_released || s->bulk_groups + 1 != s->hold_group)
        return false;
    char name[64];
    snprintf(name, sizeof name, "hold.store-bulk-%ld", s->hold_group);
    if (!s->hold_written) {
        char text[32], err[512];
        int n = snprintf(text, sizeof text, "%ld\n", s->hold_group);
        if (files_write_atomic(s->state_dir, name, text, (size_t)n, err, sizeof err) != 0) {
            log_msg(LOG_LEVEL_ERROR, "store: cannot write the hold file: %s; not holding", err);
            s->hold_released = true;
            return false;
        }
        s->hold_written = true;
        log_msg(LOG_LEVEL_NOTICE, "store: bulk lane held before group %ld (DUSTDEM_STORE_HOLD)", s->hold_group);
    }
    char path[STORE_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", s->state_dir, name);
    struct stat st;
    if (stat(path, &st) == 0 && !s->quit)
        return true;
    if (s->quit)
        unlink(path);
    s->hold_released = true;
    log_msg(LOG_LEVEL_NOTICE, "store: bulk lane released");
    return false;
}

static void *store_thread(void *arg)
{
    store *s = arg;
    store_task **v = malloc(STORE_MAIN_GROUP * sizeof *v);
    gfile *files = malloc(2 * STORE_MAIN_GROUP * sizeof *files);
    size_t (*deps)[TASK_DIRS] = malloc(STORE_MAIN_GROUP * sizeof *deps);
    size_t max = v != NULL && files != NULL && deps != NULL ? STORE_MAIN_GROUP : 1;
    store_task *one[1];
    gfile one_file[2];
    size_t one_deps[1][TASK_DIRS];
    if (max == 1) { /* out of memory at start: groups of one task, on the stack */
        free(v);
        free(files);
        free(deps);
        v = one;
        files = one_file;
        deps = one_deps;
    }
    group g;
    memset(&g, 0, sizeof g);
    pthread_mutex_lock(&s->lock);
    for (;;) {
        size_t n = take(&s->main, v, max);
        if (n == 0 && s->bulk.head != NULL && !bulk_held(s)) {
            n = take(&s->bulk, v, max < STORE_BULK_GROUP ? max : STORE_BULK_GROUP);
            s->bulk_groups += n > 0;
        }
        if (n == 0) {
            if (s->quit && s->main.head == NULL && s->bulk.head == NULL)
                break;
            if (s->bulk.head != NULL) { /* held: look at the hold file again soon */
                struct timespec until;
                clock_gettime(CLOCK_REALTIME, &until);
                until.tv_nsec += STORE_HOLD_POLL_NS;
                if (until.tv_nsec >= 1000000000L) {
                    until.tv_sec++;
                    until.tv_nsec -= 1000000000L;
                }
                pthread_cond_timedwait(&s->cond, &s->lock, &until);
            } else {
                pthread_cond_wait(&s->cond, &s->lock);
            }
            continue;
        }
        pthread_mutex_unlock(&s->lock);

        g.t = v;
        g.n = n;
        g.files = files;
        g.n_files = 0;
        g.deps = deps;
        g.n_dirs = 0;
        run_group(&g);
        for (size_t k = 0; k < n; k++) {
            store_task *t = v[k];
            event *ev = events_alloc(EV_STORE);
            if (ev != NULL) {
                ev->task = t;
                events_push(s->ev, ev);
            } else {
                log_msg(LOG_LEVEL_ERROR, "job=%s store: out of memory reporting a finished task", t->job);
                store_task_free(t);
            }
        }

        pthread_mutex_lock(&s->lock);
        s->pending -= n;
    }
    pthread_mutex_unlock(&s->lock);
    free(g.dirs);
    if (max > 1) {
        free(v);
        free(files);
        free(deps);
    }
    return NULL;
}

store *store_new(events *ev, const char *state_dir, char *err, size_t errlen)
{
    if (store_hold_check(err, errlen) != 0)
        return NULL;
    store *s = calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    s->ev = ev;
    snprintf(s->state_dir, sizeof s->state_dir, "%s", state_dir != NULL ? state_dir : ".");
    const char *hold = getenv("DUSTDEM_STORE_HOLD");
    if (hold != NULL && hold[0] != '\0')
        s->hold_group = strtol(hold + 5, NULL, 10);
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

static void push(store *s, store_task *t, bool bulk)
{
    pthread_mutex_lock(&s->lock);
    t->bulk = bulk;
    append(bulk ? &s->bulk : &s->main, t);
    s->pending++;
    pthread_cond_signal(&s->cond);
    pthread_mutex_unlock(&s->lock);
}

void store_push(store *s, store_task *t)
{
    push(s, t, false);
}

void store_push_bulk(store *s, store_task *t)
{
    push(s, t, true);
}

void store_promote(store *s, store_task *t)
{
    pthread_mutex_lock(&s->lock);
    if (t->bulk) { /* still queued there: the thread clears it when it takes the task */
        if (t->prev != NULL)
            t->prev->next = t->next;
        else
            s->bulk.head = t->next;
        if (t->next != NULL)
            t->next->prev = t->prev;
        else
            s->bulk.tail = t->prev;
        t->bulk = false;
        append(&s->main, t);
        pthread_cond_signal(&s->cond);
    }
    pthread_mutex_unlock(&s->lock);
}

size_t store_pending(store *s)
{
    pthread_mutex_lock(&s->lock);
    size_t n = s->pending;
    pthread_mutex_unlock(&s->lock);
    return n;
}
