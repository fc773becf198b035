/*
 * jobs.c -- the job table and its recovery from disk (jobs.h).
 *
 * Layout: the id index, table operations (find, add, remove, next,
 * count), the status file (encode here; decode in load_one), recovery.
 * Look-ups by id use the index (jobs.h); jobs_next and jobs_count scan the
 * table, once per scheduling decision or request, not once per job.
 */
#define _POSIX_C_SOURCE 200809L

#include "jobs.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>

#include "files.h"
#include "log.h"

int jobs_init(jobs *js, const char *state_dir, char *err, size_t errlen)
{
    memset(js, 0, sizeof *js);
    return files_state_subdir(js->root, sizeof js->root, state_dir, "jobs", err, errlen);
}

/* ------------------------------------------------------------ the index */

static job gone_slot;
#define JOBS_GONE (&gone_slot) /* a removed entry: probing goes on past it */

static size_t id_hash(const char *id)
{
    uint64_t h = dust_fnv1a(DUST_FNV1A_BASIS, id, strlen(id));
    return (size_t)(h ^ (h >> 29));
}

/* The slot holding id, or (when absent) the first free or removed slot on
 * its probe path; cap is a power of two and never full (load <= 1/2). */
static size_t idx_slot(job *const *idx, size_t cap, const char *id, bool *found)
{
    size_t mask = cap - 1, at = id_hash(id) & mask, first_gone = SIZE_MAX;
    for (;;) {
        job *e = idx[at];
        if (e == NULL) {
            *found = false;
            return first_gone != SIZE_MAX ? first_gone : at;
        }
        if (e == JOBS_GONE) {
            if (first_gone == SIZE_MAX)
                first_gone = at;
        } else if (strcmp(e->st.job, id) == 0) {
            *found = true;
            return at;
        }
        at = (at + 1) & mask;
    }
}

/* Rebuilds the index with room for n live jobs at load <= 1/2; -1 when out
 * of memory (the old index stays). */
static int idx_rebuild(jobs *js, size_t n)
{
    size_t cap = 64;
    while (cap < 2 * (n + 1))
        cap *= 2;
    job **idx = calloc(cap, sizeof *idx);
    if (idx == NULL)
        return -1;
    for (size_t i = 0; i < js->n; i++) {
        bool found;
        idx[idx_slot(idx, cap, js->v[i]->st.job, &found)] = js->v[i];
    }
    free(js->idx);
    js->idx = idx;
    js->idx_cap = cap;
    js->idx_used = js->n;
    return 0;
}

static void idx_delete(jobs *js, const job *j)
{
    if (js->idx == NULL)
        return;
    bool found;
    size_t at = idx_slot(js->idx, js->idx_cap, j->st.job, &found);
    if (found && js->idx[at] == j)
        js->idx[at] = JOBS_GONE; /* still counted in idx_used until the next rebuild */
}

/* ------------------------------------------------------------ the table */

static void job_free(job *j)
{
    if (j == NULL)
        return;
    free(j->scene_json);
    free(j);
}

void jobs_free(jobs *js)
{
    for (size_t i = 0; i < js->n; i++)
        job_free(js->v[i]);
    free(js->v);
    free(js->idx);
    js->v = NULL;
    js->idx = NULL;
    js->n = js->cap = js->idx_cap = js->idx_used = 0;
}

job *jobs_find(const jobs *js, const char *id)
{
    if (js->idx == NULL || id == NULL)
        return NULL;
    bool found;
    size_t at = idx_slot(js->idx, js->idx_cap, id, &found);
    return found ? js->idx[at] : NULL;
}

job *jobs_add(jobs *js, const char *id, const dust_scene *scene, char *scene_json, const proto_run_options *run)
{
    if (js->n == js->cap) {
        size_t cap = js->cap ? 2 * js->cap : 64;
        job **nv = realloc(js->v, cap * sizeof *nv);
        if (nv == NULL)
            return NULL;
        js->v = nv;
        js->cap = cap;
    }
    /* a slot in the index first: nothing to undo when it fails */
    if ((js->idx_used + 1) * 2 > js->idx_cap && idx_rebuild(js, js->n + 1) != 0)
        return NULL;
    job *j = calloc(1, sizeof *j);
    if (j == NULL)
        return NULL;
    proto_job_status_init(&j->st);
    snprintf(j->st.job, sizeof j->st.job, "%s", id);
    j->scene = *scene;
    j->scene_json = scene_json;
    j->run = run != NULL ? *run : proto_run_options_default();
    snprintf(j->dir, sizeof j->dir, "%s/%s", js->root, id);
    j->slot = -1;
    bool found;
    size_t at = idx_slot(js->idx, js->idx_cap, j->st.job, &found);
    if (found) { /* the caller broke the rule: keep the table consistent all the same */
        free(j);
        return NULL;
    }
    if (js->idx[at] == NULL)
        js->idx_used++;
    js->idx[at] = j;
    js->v[js->n++] = j;
    return j;
}

void jobs_remove(jobs *js, job *j)
{
    for (size_t i = 0; i < js->n; i++)
        if (js->v[i] == j) {
            idx_delete(js, j);
            memmove(&js->v[i], &js->v[i + 1], (js->n - i - 1) * sizeof *js->v);
            js->n--;
            job_free(j);
            return;
        }
}

size_t jobs_remove_marked(jobs *js)
{
    size_t kept = 0, removed = 0;
    for (size_t i = 0; i < js->n; i++) {
        job *j = js->v[i];
        if (j->doomed) {
            idx_delete(js, j);
            job_free(j);
            removed++;
        } else {
            js->v[kept++] = j;
        }
    }
    js->n = kept;
    /* many removed entries slow the probes down: start afresh (a failure keeps the old, still correct, index) */
    if (removed > 0 && js->idx_used > 2 * js->n + 64)
        idx_rebuild(js, js->n);
    return removed;
}

bool jobs_before(const job *a, const job *b)
{
    if (a->st.priority != b->st.priority)
        return a->st.priority > b->st.priority;
    if (a->st.submitted != b->st.submitted)
        return a->st.submitted < b->st.submitted;
    if (a->round != b->round)
        return a->round < b->round;
    return a->cost < b->cost;
}

job *jobs_next(const jobs *js)
{
    job *best = NULL;
    for (size_t i = 0; i < js->n; i++) {
        job *j = js->v[i];
        if (j->st.state != PROTO_STATE_QUEUED || !j->persisted || j->slot >= 0)
            continue;
        if (best == NULL || jobs_before(j, best))
            best = j;
    }
    return best;
}

size_t jobs_count(const jobs *js, proto_job_state state)
{
    size_t n = 0;
    for (size_t i = 0; i < js->n; i++)
        n += js->v[i]->st.state == state;
    return n;
}

char *jobs_status_json(const job *j, char *err, size_t errlen)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_STATUS, true);
    m.jobs = (proto_job_status *)&j->st;
    m.n_jobs = 1;
    size_t len;
    char *text = proto_encode(&m, &len, err, errlen);
    return text;
}

void jobs_random_token(char *out, size_t cap)
{
    static const char chars[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    if (cap == 0)
        return;
    size_t n = cap - 1;
    unsigned char rnd[256];
    if (n > sizeof rnd)
        n = sizeof rnd;
    size_t got = 0;
    while (got < n) {
        ssize_t r = getrandom(rnd + got, n - got, 0);
        if (r > 0)
            got += (size_t)r;
        else if (errno != EINTR) {
            /* no entropy source: time and a counter are unique enough here */
            static unsigned counter;
            struct timespec ts;
            clock_gettime(CLOCK_REALTIME, &ts);
            unsigned long long v = ((unsigned long long)ts.tv_sec * 1000000000ULL + (unsigned long long)ts.tv_nsec) ^
                                   (unsigned long long)++counter << 40;
            for (size_t k = 0; k < n; k++, v = v * 6364136223846793005ULL + 1442695040888963407ULL)
                rnd[k] = (unsigned char)(v >> 56);
            got = n;
        }
    }
    for (size_t k = 0; k < n; k++)
        out[k] = chars[rnd[k] % (sizeof chars - 1)];
    out[n] = '\0';
}

double jobs_estimate_particles(const dust_scene *sc)
{
    return dust_scene_particle_estimate(sc);
}

/* ------------------------------------------------------------ recovery */

static bool file_exists(const char *dir, const char *name)
{
    char path[STORE_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

/* Loads one folder; false (with the reason logged) when it is not a job. */
static bool load_one(jobs *js, const char *id)
{
    char dir[STORE_PATH_MAX], path[STORE_PATH_MAX + 32], err[1024];
    snprintf(dir, sizeof dir, "%s/%s", js->root, id);

    snprintf(path, sizeof path, "%s/scene.json", dir);
    char *scene_text = NULL;
    size_t len = 0;
    if (files_read_all(path, PROTO_MAX_REQUEST, &scene_text, &len, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_WARNING, "job=%s skipped at start: %s", id, err);
        return false;
    }
    dust_scene scene;
    proto_run_options run = proto_run_options_default();
    if (proto_scene_parse_run(scene_text, len, &scene, &run, err, sizeof err) != DUST_OK) {
        log_msg(LOG_LEVEL_WARNING, "job=%s skipped at start: %s: %s", id, path, err);
        free(scene_text);
        return false;
    }

    job *j = jobs_add(js, id, &scene, scene_text, &run);
    if (j == NULL) {
        log_msg(LOG_LEVEL_ERROR, "job=%s skipped at start: out of memory", id);
        free(scene_text);
        return false;
    }
    j->persisted = true;
    dust_scene resolved = scene;
    if (dust_scene_resolve(&resolved, err, sizeof err) == DUST_OK && isfinite(resolved.stop.max_time))
        j->st.max_time = resolved.stop.max_time; /* NaN for a target read from a file: known once it runs */

    snprintf(path, sizeof path, "%s/status.json", dir);
    char *status_text = NULL;
    bool have_status = false;
    if (files_read_all(path, PROTO_MAX_REQUEST, &status_text, &len, err, sizeof err) == 0) {
        proto_msg m;
        proto_status ps = proto_decode(status_text, len, true, &m, err, sizeof err);
        if (ps == PROTO_OK && m.op == PROTO_OP_STATUS && m.n_jobs == 1 && strcmp(m.jobs[0].job, id) == 0) {
            j->st = m.jobs[0];
            have_status = true;
        } else if (ps == PROTO_OK) {
            snprintf(err, sizeof err, "%.900s is not the status of job %s", path, id);
        }
        proto_msg_free(&m);
        free(status_text);
    }
    if (!have_status) {
        log_msg(LOG_LEVEL_WARNING, "job=%s has no readable status (%s); queued again", id, err);
        struct stat stt;
        j->st.submitted = stat(dir, &stt) == 0 ? (double)stt.st_mtime : 0.0;
        j->st.state = PROTO_STATE_QUEUED;
    }

    bool result = file_exists(dir, "result.json");
    switch (j->st.state) {
    case PROTO_STATE_DONE:
        if (!result) {
            log_msg(LOG_LEVEL_WARNING, "job=%s is done but result.json is missing; run again", id);
            j->st.state = PROTO_STATE_QUEUED;
            j->resume = true;
        }
        break;
    case PROTO_STATE_QUEUED:
    case PROTO_STATE_RUNNING:
        if (result) {
            log_msg(LOG_LEVEL_NOTICE, "job=%s finished just before the daemon stopped; done", id);
            j->st.state = PROTO_STATE_DONE;
        } else {
            if (j->st.state == PROTO_STATE_RUNNING)
                snprintf(j->st.message, sizeof j->st.message, "interrupted at step %lld; resumes from its newest "
                                                              "checkpoint", (long long)j->st.step);
            j->st.state = PROTO_STATE_QUEUED;
            j->resume = true;
        }
        break;
    case PROTO_STATE_FAILED:
    case PROTO_STATE_CANCELLED:
    case PROTO_STATE_COUNT:
        break;
    }
    j->st.steps_per_s = NAN;
    j->st.eta_s = NAN;
    j->st.eta_decidable_s = NAN;
    return true;
}

static int by_submitted(const void *a, const void *b)
{
    const job *x = *(job *const *)a, *y = *(job *const *)b;
    if (x->st.submitted != y->st.submitted)
        return x->st.submitted < y->st.submitted ? -1 : 1;
    return strcmp(x->st.job, y->st.job);
}

typedef struct load_scan {
    jobs *js;
    size_t loaded;
} load_scan;

/* One entry of STATE/jobs (files_scan_dir). */
static void load_entry(const char *name, void *ctx)
{
    load_scan *sc = ctx;
    char why[256];
    if (!proto_job_id_valid(name, why, sizeof why)) {
        log_msg(LOG_LEVEL_WARNING, "ignoring %s/%s at start: %s", sc->js->root, name, why);
        return;
    }
    if (jobs_find(sc->js, name) == NULL)
        sc->loaded += load_one(sc->js, name);
}

size_t jobs_load(jobs *js)
{
    load_scan sc = {js, 0};
    char err[sizeof js->root + 256];
    if (files_scan_dir(js->root, load_entry, &sc, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        return 0;
    }
    if (js->n > 1)
        qsort(js->v, js->n, sizeof *js->v, by_submitted);
    return sc.loaded;
}

bool jobs_cost_usable(const job *j)
{
    return j->st.state == PROTO_STATE_DONE && j->st.n_particles > 0 && j->st.step > 0 && j->st.wall_seconds > 0 &&
           j->st.max_steps > 0;
}

double jobs_measured_rate(const jobs *js, size_t *n)
{
    double wall = 0, work = 0;
    size_t used = 0;
    for (size_t i = 0; i < js->n; i++) {
        const job *j = js->v[i];
        if (!jobs_cost_usable(j))
            continue;
        wall += j->st.wall_seconds;
        work += (double)j->st.n_particles * (double)j->st.step;
        used++;
    }
    *n = used;
    return used > 0 && wall > 0 ? work / wall : NAN;
}
