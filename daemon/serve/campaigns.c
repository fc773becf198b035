/*
 * campaigns.c -- the campaign table, its recovery, and the status with the
 * cost model (campaigns.h).
 *
 * Layout: the table (find, add, remove, tie); state.json; recovery; run and
 * campaign states; the cost model and the status reply.  Like jobs.c, no
 * function here touches the disk after start-up: the loop writes through
 * the store thread.
 */
#define _POSIX_C_SOURCE 200809L

#include "campaigns.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "files.h"
#include "json.h"
#include "log.h"

int campaigns_init(campaigns *cs, const char *state_dir, char *err, size_t errlen)
{
    memset(cs, 0, sizeof *cs);
    return files_state_subdir(cs->root, sizeof cs->root, state_dir, "campaigns", err, errlen);
}

static void campaign_free(campaign *c)
{
    if (c == NULL)
        return;
    for (size_t i = 0; c->jobs != NULL && i < c->def->n_runs; i++)
        if (c->jobs[i] != NULL)
            c->jobs[i]->campaign = NULL;
    free(c->jobs);
    free(c->create_order);
    free(c->results);
    free(c->n_est);
    free(c->steps_est);
    search_state_free(c->search);
    proto_campaign_destroy(&c->def);
    free(c);
}

void campaigns_free(campaigns *cs)
{
    for (size_t i = 0; i < cs->n; i++)
        campaign_free(cs->v[i]);
    free(cs->v);
    cs->v = NULL;
    cs->n = cs->cap = 0;
}

campaign *campaigns_find(const campaigns *cs, const char *id)
{
    for (size_t i = 0; i < cs->n; i++)
        if (strcmp(cs->v[i]->def->name, id) == 0)
            return cs->v[i];
    return NULL;
}

campaign *campaigns_add(campaigns *cs, proto_campaign *def, double submitted, int64_t priority)
{
    if (cs->n == cs->cap) {
        size_t cap = cs->cap ? 2 * cs->cap : 16;
        campaign **nv = realloc(cs->v, cap * sizeof *nv);
        if (nv == NULL) {
            proto_campaign_destroy(&def);
            return NULL;
        }
        cs->v = nv;
        cs->cap = cap;
    }
    campaign *c = calloc(1, sizeof *c);
    size_t n = def->n_runs + 1;
    if (c != NULL) {
        c->def = def;
        c->jobs = calloc(n, sizeof *c->jobs);
        c->results = calloc(n, sizeof *c->results);
        c->n_est = calloc(n, sizeof *c->n_est);
        c->steps_est = calloc(n, sizeof *c->steps_est);
        if (def->search.on)
            c->search = search_state_new(def);
    }
    if (c == NULL || c->jobs == NULL || c->results == NULL || c->n_est == NULL || c->steps_est == NULL ||
        (def->search.on && c->search == NULL)) {
        if (c != NULL)
            campaign_free(c);
        else
            proto_campaign_destroy(&def);
        return NULL;
    }
    snprintf(c->dir, sizeof c->dir, "%s/%s", cs->root, def->name);
    c->submitted = submitted;
    c->priority = priority;
    /* the estimates of every run from its resolved scene: particles, and steps to max_time */
    for (size_t i = 0; i < def->n_runs; i++) {
        const dust_scene *sc = &def->runs[i].resolved;
        c->n_est[i] = (int64_t)llround(jobs_estimate_particles(sc));
        double dt = sc->time_step * dust_time_unit(&sc->material);
        double steps = dt > 0 ? ceil(sc->stop.max_time / dt) : 1.0;
        c->steps_est[i] = steps >= 1 && steps < 9e15 ? (int64_t)steps : 1;
    }
    cs->v[cs->n++] = c;
    return c;
}

void campaigns_remove(campaigns *cs, campaign *c)
{
    for (size_t i = 0; i < cs->n; i++)
        if (cs->v[i] == c) {
            memmove(&cs->v[i], &cs->v[i + 1], (cs->n - i - 1) * sizeof *cs->v);
            cs->n--;
            campaign_free(c);
            return;
        }
}

void campaigns_tie(campaign *c, size_t run, job *j)
{
    c->jobs[run] = j;
    j->campaign = c;
    j->run_index = run;
    j->round = c->def->runs[run].run;
    j->cost = (double)c->n_est[run] * (double)c->steps_est[run];
}

static const campaign *order_of; /* qsort has no context argument; the loop is one thread */

static int by_order(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    const campaign *c = order_of;
    unsigned rx = c->def->runs[x].run, ry = c->def->runs[y].run;
    if (rx != ry)
        return rx < ry ? -1 : 1;
    double cx = (double)c->n_est[x] * (double)c->steps_est[x], cy = (double)c->n_est[y] * (double)c->steps_est[y];
    if (cx != cy)
        return cx < cy ? -1 : 1;
    return x < y ? -1 : (x > y ? 1 : 0);
}

size_t *campaigns_order(const campaign *c)
{
    size_t *v = malloc((c->def->n_runs + 1) * sizeof *v);
    if (v == NULL)
        return NULL;
    for (size_t i = 0; i < c->def->n_runs; i++)
        v[i] = i;
    order_of = c;
    qsort(v, c->def->n_runs, sizeof *v, by_order);
    order_of = NULL;
    return v;
}

void campaigns_untie(job *j)
{
    if (j->campaign != NULL && j->run_index < j->campaign->def->n_runs && j->campaign->jobs[j->run_index] == j)
        j->campaign->jobs[j->run_index] = NULL;
    j->campaign = NULL;
}

/* ------------------------------------------------------------ state.json */

char *campaigns_state_json(const campaign *c)
{
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && proto_json_add_number(o, "submitted", c->submitted) != NULL &&
              proto_json_add_int(o, "priority", c->priority) != NULL &&
              cJSON_AddBoolToObject(o, "cancelled", c->cancelled) != NULL;
    char *text = ok ? proto_json_file_text(o) : NULL;
    cJSON_Delete(o);
    return text;
}

/* Reads state.json; false (with err) when it is missing or damaged. */
static bool read_state(const char *dir, double *submitted, int64_t *priority, bool *cancelled, char *err,
                       size_t errlen)
{
    char path[STORE_PATH_MAX + 16], *text = NULL;
    size_t len = 0;
    snprintf(path, sizeof path, "%s/state.json", dir);
    if (files_read_all(path, 1 << 16, &text, &len, err, errlen) != 0)
        return false;
    cJSON *o = proto_json_parse_document(text, len, "state.json", err, errlen);
    free(text);
    if (o == NULL)
        return false;
    const cJSON *s = cJSON_GetObjectItemCaseSensitive(o, "submitted");
    const cJSON *p = cJSON_GetObjectItemCaseSensitive(o, "priority");
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, "cancelled");
    bool ok = cJSON_IsNumber(s) && isfinite(s->valuedouble) && cJSON_IsNumber(p) &&
              p->valuedouble >= PROTO_PRIORITY_MIN && p->valuedouble <= PROTO_PRIORITY_MAX &&
              p->valuedouble == floor(p->valuedouble) && cJSON_IsBool(x);
    if (ok) {
        *submitted = s->valuedouble;
        *priority = (int64_t)p->valuedouble;
        *cancelled = cJSON_IsTrue(x) != 0;
    } else {
        snprintf(err, errlen, "%.900s lacks submitted, priority or cancelled", path);
    }
    cJSON_Delete(o);
    return ok;
}

/* ------------------------------------------------------------ recovery */

static bool load_one(campaigns *cs, jobs *js, const char *id)
{
    char dir[STORE_PATH_MAX], path[STORE_PATH_MAX + 32], err[1024];
    snprintf(dir, sizeof dir, "%s/%s", cs->root, id);
    snprintf(path, sizeof path, "%s/campaign.json", dir);
    char *text = NULL;
    size_t len = 0;
    if (files_read_all(path, PROTO_CAMPAIGN_MAX_BYTES, &text, &len, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_WARNING, "campaign=%s skipped at start: %s", id, err);
        return false;
    }
    proto_campaign *def = NULL;
    dust_status ds = proto_campaign_parse(text, len, &def, err, sizeof err);
    free(text);
    if (ds != DUST_OK) {
        log_msg(LOG_LEVEL_WARNING, "campaign=%s skipped at start: %s: %s", id, path, err);
        return false;
    }
    if (strcmp(def->name, id) != 0) {
        log_msg(LOG_LEVEL_WARNING, "campaign=%s skipped at start: %s names campaign '%s'", id, path, def->name);
        proto_campaign_destroy(&def);
        return false;
    }
    double submitted = 0;
    int64_t priority = 0;
    bool cancelled = false;
    if (!read_state(dir, &submitted, &priority, &cancelled, err, sizeof err)) {
        struct stat sb;
        submitted = stat(path, &sb) == 0 ? (double)sb.st_mtime : 0.0;
        log_msg(LOG_LEVEL_WARNING, "campaign=%s has no readable state (%s); taken as submitted when campaign.json "
                                   "was written, not cancelled",
                id, err);
    }
    campaign *c = campaigns_add(cs, def, submitted, priority);
    if (c == NULL) {
        log_msg(LOG_LEVEL_ERROR, "campaign=%s skipped at start: out of memory", id);
        return false;
    }
    c->cancelled = cancelled;
    c->stored = true;
    size_t tied = c->search != NULL ? search_tie_loaded(c, js) : 0;
    for (size_t i = 0; c->search == NULL && i < c->def->n_runs; i++) {
        const proto_campaign_run *r = &c->def->runs[i];
        job *j = jobs_find(js, r->id);
        if (j == NULL)
            continue;
        if (j->scene_json == NULL || strcmp(j->scene_json, r->scene_json) != 0) {
            log_msg(LOG_LEVEL_WARNING, "campaign=%s: job %s holds another scene than the campaign's run; it is "
                                       "left out of the campaign",
                    id, r->id);
            continue;
        }
        campaigns_tie(c, i, j);
        tied++;
    }
    log_msg(LOG_LEVEL_INFO, "campaign=%s: %zu runs, %zu with their jobs%s", id, c->def->n_runs, tied,
            c->cancelled ? " (cancelled)" : "");
    return true;
}

static int by_submitted(const void *a, const void *b)
{
    const campaign *x = *(campaign *const *)a, *y = *(campaign *const *)b;
    if (x->submitted != y->submitted)
        return x->submitted < y->submitted ? -1 : 1;
    return strcmp(x->def->name, y->def->name);
}

typedef struct load_scan {
    campaigns *cs;
    jobs *js;
    size_t loaded;
} load_scan;

/* One entry of STATE/campaigns (files_scan_dir). */
static void load_entry(const char *name, void *ctx)
{
    load_scan *sc = ctx;
    char why[256];
    if (!proto_job_id_valid(name, why, sizeof why) || strlen(name) > PROTO_CAMPAIGN_NAME_MAX) {
        log_msg(LOG_LEVEL_WARNING, "ignoring %s/%s at start: not a campaign name", sc->cs->root, name);
        return;
    }
    if (campaigns_find(sc->cs, name) == NULL)
        sc->loaded += load_one(sc->cs, sc->js, name);
}

size_t campaigns_load(campaigns *cs, jobs *js)
{
    load_scan sc = {cs, js, 0};
    char err[sizeof cs->root + 256];
    if (files_scan_dir(cs->root, load_entry, &sc, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        return 0;
    }
    if (cs->n > 1)
        qsort(cs->v, cs->n, sizeof *cs->v, by_submitted);
    return sc.loaded;
}

/* -------------------------------------------------------------- states */

proto_job_state campaigns_run_state(const campaign *c, size_t run)
{
    const job *j = c->jobs[run];
    if (j != NULL)
        return j->st.state;
    return c->cancelled ? PROTO_STATE_CANCELLED : PROTO_STATE_QUEUED;
}

static void counts(const campaign *c, int64_t n[PROTO_STATE_COUNT])
{
    memset(n, 0, PROTO_STATE_COUNT * sizeof *n);
    for (size_t i = 0; i < c->def->n_runs; i++)
        if (search_run_chosen(c, i))
            n[campaigns_run_state(c, i)]++;
}

proto_job_state campaigns_state(const campaign *c)
{
    if (c->cancelled)
        return PROTO_STATE_CANCELLED;
    int64_t n[PROTO_STATE_COUNT];
    counts(c, n);
    if (n[PROTO_STATE_QUEUED] == 0 && n[PROTO_STATE_RUNNING] == 0 && (c->search == NULL || search_done(c)))
        return PROTO_STATE_DONE;
    return n[PROTO_STATE_RUNNING] > 0 ? PROTO_STATE_RUNNING : PROTO_STATE_QUEUED;
}

void campaigns_summary(const campaign *c, proto_campaign_summary *out)
{
    proto_campaign_summary_init(out);
    snprintf(out->campaign, sizeof out->campaign, "%s", c->def->name);
    out->state = campaigns_state(c);
    out->submitted = c->submitted;
    int64_t n[PROTO_STATE_COUNT];
    counts(c, n);
    out->runs = 0;
    for (size_t i = 0; i < c->def->n_runs; i++)
        out->runs += search_run_chosen(c, i);
    out->queued = n[PROTO_STATE_QUEUED];
    out->running = n[PROTO_STATE_RUNNING];
    out->done = n[PROTO_STATE_DONE];
    out->failed = n[PROTO_STATE_FAILED];
    out->cancelled = n[PROTO_STATE_CANCELLED];
}

/* ---------------------------------------------------------- cost model */

typedef struct cost_model {
    double k;        /* wall s per particle-step; NaN uncalibrated */
    size_t n;        /* done jobs it was calibrated on */
    double fraction; /* predicted steps / max_steps of a run */
} cost_model;

/* The rate is the Slurm executor's (jobs_measured_rate); the fraction of
 * max_steps a run takes is the campaign's own done runs', else every done
 * job's. */
static void calibrate(const jobs *js, const campaign *c, cost_model *m)
{
    double rate = jobs_measured_rate(js, &m->n), f_all = 0, f_own = 0;
    size_t n_own = 0;
    m->k = rate > 0 && isfinite(rate) ? 1.0 / rate : NAN;
    for (size_t i = 0; i < js->n; i++) {
        const job *j = js->v[i];
        if (!jobs_cost_usable(j))
            continue;
        double f = (double)j->st.step / (double)j->st.max_steps;
        f_all += f;
        if (j->campaign == c) {
            f_own += f;
            n_own++;
        }
    }
    m->fraction = n_own > 0 ? f_own / (double)n_own : (m->n > 0 ? f_all / (double)m->n : 1.0);
}

int campaigns_status(const campaign *c, const jobs *js, int workers, proto_msg *reply)
{
    const proto_campaign *def = c->def;
    proto_run_status *runs = calloc(def->n_runs + 1, sizeof *runs);
    if (runs == NULL)
        return -1;
    cost_model m;
    calibrate(js, c, &m);
    double left = 0, longest = 0;
    bool open = false;
    size_t n_out = 0;
    for (size_t i = 0; i < def->n_runs; i++) {
        const proto_campaign_run *r = &def->runs[i];
        const job *j = c->jobs[i];
        if (!search_run_chosen(c, i))
            continue; /* a search's slot not chosen (yet) */
        proto_run_status *o = &runs[n_out++];
        proto_run_status_init(o);
        o->x = search_run_x(c, i);
        snprintf(o->job, sizeof o->job, "%s", r->id);
        o->point = (int64_t)r->point;
        o->run = (int64_t)r->run;
        o->state = campaigns_run_state(c, i);
        o->n_particles = c->n_est[i];
        o->max_steps = c->steps_est[i];
        if (j != NULL) {
            if (j->st.n_particles != PROTO_NONE)
                o->n_particles = j->st.n_particles;
            if (j->st.max_steps != PROTO_NONE)
                o->max_steps = j->st.max_steps;
            o->step = j->st.step;
            o->n_largest = j->st.n_largest;
            o->wall_seconds = j->st.wall_seconds;
        }
        const campaign_result *res = &c->results[i];
        if (o->state == PROTO_STATE_DONE && res->known) {
            o->n_largest = res->n_largest;
            o->f_gro = res->f_gro;
            snprintf(o->outcome, sizeof o->outcome, "%s", res->outcome);
        }
        if (isnan(m.k))
            continue;
        double steps = m.fraction * (double)o->max_steps;
        o->predicted_s = m.k * (double)o->n_particles * steps;
        if (o->state == PROTO_STATE_QUEUED || o->state == PROTO_STATE_RUNNING) {
            double rest = steps - (double)o->step;
            double s = m.k * (double)o->n_particles * (rest > 0 ? rest : 0.0);
            left += s;
            longest = s > longest ? s : longest;
            open = true;
        }
    }
    reply->runs = runs;
    reply->n_runs = n_out;
    if (search_status_groups(c, reply) != 0) {
        free(runs);
        reply->runs = NULL;
        reply->n_runs = 0;
        return -1;
    }
    reply->workers = workers;
    reply->calibrated_on = (int64_t)m.n;
    reply->cost_per_particle_step = m.k;
    if (!isnan(m.k)) {
        reply->remaining_s = left;
        double spread = workers > 0 ? left / workers : left;
        reply->eta_s = open ? (spread > longest ? spread : longest) : 0.0;
    }
    return 0;
}
