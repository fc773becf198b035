/*
 * search_campaigns.c -- threshold-search campaigns in `dustdemd serve`: the
 * slots of each group, their states for the slot rule, the release of the
 * slots it chooses as jobs, the recovery of a search after a restart, and
 * the status (search_campaigns.h).
 *
 * Layout: the state; a slot's state for the rule; the table's queries
 * (chosen, done, tie at load, status); the server's part (submit checks,
 * release, advance).
 */
#define _GNU_SOURCE

#include "search_campaigns.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "serve_internal.h"

#include "json.h"
#include "log.h"
#include "particles.h"
#include "report_search.h"
#include "search.h"

/* Groups planned per call (a plan takes milliseconds): a search of many
 * groups is planned over several turns of the loop, which goes on answering
 * requests in between. */
#define SEARCH_GROUPS_PER_TURN 8

/* One group: its chosen prefix and what the last plan said. */
typedef struct search_group {
    unsigned n_chosen;       /* slots 1..n_chosen have their x (chosen by the plan in this server's life) */
    bool planned;            /* planned at least once */
    size_t last_finished;    /* finished slots among the chosen when it was last planned */
    dust_search_phase phase;
    bool done;
    bool summary_ok;
    dust_search_summary sum;
    unsigned finished;       /* as of the last plan */
    bool failed;             /* the plan refused (logged once): the group stays as it is */
} search_group;

struct search_state {
    dust_search_spec spec;   /* lo, hi, target, budget, batch, precision; the cost is set per call */
    search_group *groups;    /* per point */
    double *x;               /* per run: the x chosen for it (NaN: not chosen) */
    double *x_loaded;        /* per run: the x of the job tied to it at load (NaN none) */
    bool *bad;               /* per run: chosen, but void for the rule (no job could be made, another scene) */
};

/* The spec of a group is report_search_spec's, the one every driver of a
 * search builds (`dustdemd campaign next`, the report): the same outcomes
 * choose the same points everywhere. */

search_state *search_state_new(const proto_campaign *def)
{
    search_state *ss = calloc(1, sizeof *ss);
    if (ss == NULL)
        return NULL;
    report_search_spec(def, 0, NULL, &ss->spec); /* without the cost: the posterior's spec */
    ss->groups = calloc(def->n_points + 1, sizeof *ss->groups);
    ss->x = malloc((def->n_runs + 1) * sizeof *ss->x);
    ss->x_loaded = malloc((def->n_runs + 1) * sizeof *ss->x_loaded);
    ss->bad = calloc(def->n_runs + 1, sizeof *ss->bad);
    if (ss->groups == NULL || ss->x == NULL || ss->x_loaded == NULL || ss->bad == NULL) {
        search_state_free(ss);
        return NULL;
    }
    for (size_t i = 0; i < def->n_runs; i++)
        ss->x[i] = ss->x_loaded[i] = NAN;
    return ss;
}

void search_state_free(search_state *ss)
{
    if (ss == NULL)
        return;
    free(ss->groups);
    free(ss->x);
    free(ss->x_loaded);
    free(ss->bad);
    free(ss);
}

/* ------------------------------------------------------- slot states */

/* The state of chosen run i for the slot rule. */
static dust_search_state slot_state(const campaign *c, size_t i)
{
    const search_state *ss = c->search;
    if (ss->bad[i])
        return DUST_SEARCH_VOID;
    const job *j = c->jobs[i];
    if (j == NULL)
        return DUST_SEARCH_PENDING; /* its job is being made (or its folder is written again) */
    switch (j->st.state) {
    case PROTO_STATE_QUEUED:
    case PROTO_STATE_RUNNING:
        return DUST_SEARCH_PENDING;
    case PROTO_STATE_FAILED:
    case PROTO_STATE_CANCELLED:
        return DUST_SEARCH_VOID;
    case PROTO_STATE_DONE: {
        const campaign_result *res = &c->results[i];
        if (res->unreadable)
            return DUST_SEARCH_VOID;
        if (!res->known)
            return DUST_SEARCH_PENDING; /* its result is being read */
        int y = proto_campaign_search_outcome(c->def, res->outcome);
        return y == 1 ? DUST_SEARCH_SUCCESS : y == 0 ? DUST_SEARCH_FAILURE : DUST_SEARCH_VOID;
    }
    default:
        return DUST_SEARCH_PENDING;
    }
}

/* The chosen slots of group g as the rule sees them; returns their count. */
static unsigned group_slots(const campaign *c, size_t g, dust_search_slot *slots, size_t *finished)
{
    const search_state *ss = c->search;
    size_t base = g * c->def->runs_per_point;
    unsigned n = ss->groups[g].n_chosen;
    *finished = 0;
    for (unsigned k = 0; k < n; k++) {
        slots[k].x = ss->x[base + k];
        slots[k].state = slot_state(c, base + k);
        *finished += slots[k].state != DUST_SEARCH_PENDING;
    }
    return n;
}

/* ------------------------------------------------------------ queries */

bool search_run_chosen(const campaign *c, size_t run)
{
    if (c->search == NULL)
        return true;
    size_t g = run / c->def->runs_per_point, k = run % c->def->runs_per_point;
    return k < c->search->groups[g].n_chosen;
}

double search_run_x(const campaign *c, size_t run)
{
    return c->search != NULL && search_run_chosen(c, run) ? c->search->x[run] : NAN;
}

bool search_done(const campaign *c)
{
    if (c->search == NULL)
        return false;
    for (size_t g = 0; g < c->def->n_points; g++)
        if (!c->search->groups[g].done)
            return false;
    return true;
}

/* The value at a dotted path of a scene's JSON, or NaN. */
static double scene_number(const char *scene_json, const char *path)
{
    cJSON *root = cJSON_Parse(scene_json);
    if (root == NULL)
        return NAN;
    char buf[PROTO_CAMPAIGN_PATH_MAX + 1];
    snprintf(buf, sizeof buf, "%s", path);
    const cJSON *at = root;
    for (char *save = NULL, *part = strtok_r(buf, ".", &save); part != NULL && at != NULL;
         part = strtok_r(NULL, ".", &save))
        at = cJSON_IsObject(at) ? cJSON_GetObjectItemCaseSensitive(at, part) : NULL;
    double v = cJSON_IsNumber(at) ? at->valuedouble : NAN;
    cJSON_Delete(root);
    return v;
}

size_t search_tie_loaded(campaign *c, jobs *js)
{
    search_state *ss = c->search;
    size_t tied = 0;
    for (size_t i = 0; i < c->def->n_runs; i++) {
        const proto_campaign_run *r = &c->def->runs[i];
        job *j = jobs_find(js, r->id);
        if (j == NULL || j->scene_json == NULL)
            continue;
        double x = scene_number(j->scene_json, c->def->search.key);
        proto_campaign_run slot;
        memset(&slot, 0, sizeof slot);
        char err[PROTO_TEXT_MAX];
        bool same = !isnan(x) && proto_campaign_slot(c->def, i, x, &slot, err, sizeof err) == DUST_OK &&
                    strcmp(slot.scene_json, j->scene_json) == 0;
        if (!isnan(x) && !same && slot.scene_json == NULL)
            log_msg(LOG_LEVEL_WARNING, "campaign=%s: job %s: %s", c->def->name, r->id, err);
        proto_campaign_run_clear(&slot);
        if (!same) {
            log_msg(LOG_LEVEL_WARNING, "campaign=%s: job %s holds another scene than the search's slot; it is left "
                                       "out of the campaign",
                    c->def->name, r->id);
            continue;
        }
        campaigns_tie(c, i, j);
        ss->x_loaded[i] = x;
        tied++;
    }
    return tied;
}

int search_status_groups(const campaign *c, proto_msg *reply)
{
    const search_state *ss = c->search;
    if (ss == NULL)
        return 0;
    size_t n = c->def->n_points;
    proto_search_group *gs = calloc(n + 1, sizeof *gs);
    if (gs == NULL)
        return -1;
    for (size_t g = 0; g < n; g++) {
        const search_group *sg = &ss->groups[g];
        proto_search_group *o = &gs[g];
        proto_search_group_init(o);
        o->point = (int64_t)g;
        o->runs = sg->n_chosen;
        o->finished = sg->finished;
        snprintf(o->phase, sizeof o->phase, "%s", dust_search_phase_name(sg->phase));
        o->stopped = sg->phase != DUST_SEARCH_SEARCHING;
        o->done = sg->done;
        if (sg->summary_ok) {
            o->successes = sg->sum.n_success;
            o->failures = sg->sum.n_failure;
        }
        if (sg->summary_ok && sg->sum.n_success + sg->sum.n_failure > 0) {
            o->x_c = sg->sum.mean;
            o->x_sd = sg->sum.sd;
            o->ci68_lo = sg->sum.ci68[0];
            o->ci68_hi = sg->sum.ci68[1];
            o->ci95_lo = sg->sum.ci95[0];
            o->ci95_hi = sg->sum.ci95[1];
        }
    }
    reply->groups = gs;
    reply->n_groups = n;
    return 0;
}

/* ------------------------------------------------------------- server */

int search_check_submit(server *s, const proto_campaign *def, proto_error_code *code, char *err, size_t errlen)
{
    dust_search_spec spec;
    report_search_spec(def, 0, NULL, &spec);
    char msg[PROTO_TEXT_MAX];
    if (dust_search_check(&spec, msg, sizeof msg) != DUST_SEARCH_OK) {
        *code = PROTO_E_INVALID_SCENE;
        snprintf(err, errlen, "campaign.%s", msg);
        return -1;
    }
    for (size_t i = 0; i < def->n_runs; i++)
        if (jobs_find(&s->jobs, def->runs[i].id) != NULL) {
            *code = PROTO_E_CONFLICT;
            snprintf(err, errlen, "job id '%s' (slot %u of group %zu of the search) is taken by another job",
                     def->runs[i].id, def->runs[i].run, def->runs[i].point);
            return -1;
        }
    for (size_t g = 0; g < def->n_points; g++)
        for (int e = 0; e < 2; e++) {
            proto_campaign_run r;
            size_t i = g * def->runs_per_point;
            double x = e == 0 ? def->search.lo : def->search.hi;
            if (proto_campaign_slot(def, i, x, &r, msg, sizeof msg) != DUST_OK) {
                *code = PROTO_E_INVALID_SCENE;
                snprintf(err, errlen, "%s", msg);
                return -1;
            }
            int bad = 0;
            char perr[PROTO_TEXT_MAX];
            double est = 0;
            if (!serve_engine_served(s, r.scene.engine)) {
                *code = PROTO_E_INVALID_SCENE;
                snprintf(err, errlen, "group %zu: engine: the scene asks for the %s engine, but this server runs only: "
                                      "%s (dustdemd serve --engines)",
                         g, dust_engine_name(r.scene.engine), s->cfg.engines);
                bad = 1;
            } else if (particles_refuse_paths(&r.scene, perr, sizeof perr) != 0) {
                *code = PROTO_E_INVALID_SCENE;
                snprintf(err, errlen, "group %zu: scene refused: %s", g, perr);
                bad = 1;
            } else if ((est = serve_submit_estimate(s, &r.scene)) > (double)s->cfg.max_particles) {
                *code = PROTO_E_LIMIT;
                snprintf(err, errlen, "group %zu at %s = %.17g has about %.0f particles, more than this daemon's "
                                      "limit of %d (max-particles)",
                         g, def->search.key, x, est, s->cfg.max_particles);
                bad = 1;
            }
            proto_campaign_run_clear(&r);
            if (bad)
                return -1;
        }
    size_t fresh = def->n_points * def->search.batch;
    size_t queued = jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    if (queued + fresh > (size_t)s->cfg.max_queued) {
        *code = PROTO_E_LIMIT;
        snprintf(err, errlen, "the search's first %zu jobs (batch %zu x %zu groups) would make %zu queued, more than "
                              "max-queued %d",
                 fresh, def->search.batch, def->n_points, queued + fresh, s->cfg.max_queued);
        return -1;
    }
    return 0;
}

/* "phi-crit p2 r5: radius_over_r1=12 filling_factor=0.55" (a label). */
static void slot_name(const campaign *c, size_t i, double x, char *buf, size_t cap)
{
    const proto_campaign_run *r = &c->def->runs[i];
    size_t n = (size_t)snprintf(buf, cap, "%s p%zu r%u:", c->def->name, r->point, r->run);
    char num[40];
    for (size_t k = 0; k < c->def->n_keys && n < cap; k++) {
        const char *path = c->def->keys[k].path, *dot = strrchr(path, '.');
        double v = proto_campaign_number(c->def, r->point, k);
        const char *text = isnan(v) ? proto_campaign_value(c->def, r->point, k)
                                    : proto_json_format_double(num, sizeof num, v);
        int w = snprintf(buf + n, cap - n, " %s=%s", dot ? dot + 1 : path, text);
        n += w > 0 ? (size_t)w : 0;
    }
    const char *dot = strrchr(c->def->search.key, '.');
    if (n < cap)
        snprintf(buf + n, cap - n, " %s=%s", dot ? dot + 1 : c->def->search.key,
                 proto_json_format_double(num, sizeof num, x));
}

/* Slot i chosen at x: tied to the job it already has (checked to hold the
 * same scene), or to a new job; void when neither can be. */
static void release(server *s, campaign *c, size_t i, double x)
{
    search_state *ss = c->search;
    const proto_campaign_run *run = &c->def->runs[i];
    ss->x[i] = proto_campaign_search_round(c->def, x);
    proto_campaign_run r;
    char err[PROTO_TEXT_MAX], num[40];
    if (proto_campaign_slot(c->def, i, x, &r, err, sizeof err) != DUST_OK) {
        ss->bad[i] = true;
        log_msg(LOG_LEVEL_ERROR, "campaign=%s: slot %s chosen at %s = %s has no job: %s", c->def->name, run->id,
                c->def->search.key, proto_json_format_double(num, sizeof num, x), err);
        return;
    }
    ss->x[i] = r.x;
    /* the estimates of the run at its x (the order of the queue, the cost model) */
    c->n_est[i] = (int64_t)llround(jobs_estimate_particles(&r.resolved));
    double dt = r.resolved.time_step * dust_time_unit(&r.resolved.material);
    double steps = dt > 0 ? ceil(r.resolved.stop.max_time / dt) : 1.0;
    c->steps_est[i] = steps >= 1 && steps < 9e15 ? (int64_t)steps : 1;
    job *j = c->jobs[i] != NULL ? c->jobs[i] : jobs_find(&s->jobs, r.id);
    if (j != NULL) {
        if (j->scene_json != NULL && strcmp(j->scene_json, r.scene_json) == 0 &&
            (j->campaign == NULL || j->campaign == c)) {
            campaigns_tie(c, i, j);
            if (!isnan(ss->x_loaded[i]))
                log_msg(LOG_LEVEL_INFO, "campaign=%s: slot %s chosen again at %s = %s: its job is kept (%s)",
                        c->def->name, run->id, c->def->search.key, proto_json_format_double(num, sizeof num, r.x),
                        proto_state_name(j->st.state));
        } else {
            if (j->campaign == c)
                campaigns_untie(j);
            ss->bad[i] = true;
            log_msg(LOG_LEVEL_WARNING, "campaign=%s: job %s holds another scene than the search chose for it (%s = "
                                       "%s); it is left out, and the slot counts as a run without an outcome",
                    c->def->name, run->id, c->def->search.key, proto_json_format_double(num, sizeof num, r.x));
        }
        proto_campaign_run_clear(&r);
        return;
    }
    if (c->cancelled || s->stopping) { /* no new job for a cancelled search, or while the server stops */
        proto_campaign_run_clear(&r);
        return;
    }
    char name[PROTO_NAME_MAX + 1], note[320];
    slot_name(c, i, r.x, name, sizeof name);
    snprintf(note, sizeof note, "campaign %s, search slot %u of group %zu at %s = %s", c->def->name, run->run,
             run->point, c->def->search.key, proto_json_format_double(num, sizeof num, r.x));
    char *text = strdup(r.scene_json);
    j = text != NULL ? serve_create_job(s, r.id, &r.scene, text, name, c->priority, c->submitted, NULL, c->def->name, note,
                                  err, sizeof err)
                     : NULL;
    if (j == NULL) {
        ss->bad[i] = true;
        log_msg(LOG_LEVEL_ERROR, "campaign=%s: slot %s (%s = %s) has no job: %s", c->def->name, run->id,
                c->def->search.key, num, text != NULL ? err : "out of memory");
    } else {
        campaigns_tie(c, i, j);
    }
    proto_campaign_run_clear(&r);
}

/* Plans group g until it chooses nothing more, releasing what it chooses. */
static void advance_group(server *s, campaign *c, size_t g)
{
    search_state *ss = c->search;
    search_group *sg = &ss->groups[g];
    size_t budget = c->def->runs_per_point, base = g * budget;
    dust_search_slot *slots = malloc((budget + 1) * sizeof *slots);
    if (slots == NULL) {
        log_msg(LOG_LEVEL_ERROR, "campaign=%s: out of memory planning group %zu", c->def->name, g);
        return;
    }
    report_search_cost cc;
    dust_search_spec spec;
    report_search_spec(c->def, g, &cc, &spec);
    char msg[PROTO_TEXT_MAX];
    for (;;) {
        size_t finished = 0;
        unsigned n = group_slots(c, g, slots, &finished);
        dust_search_plan_out out;
        if (dust_search_plan(&spec, slots, n, &out, msg, sizeof msg) != DUST_SEARCH_OK) {
            if (!sg->failed)
                log_msg(LOG_LEVEL_ERROR, "campaign=%s: group %zu cannot be planned: %s", c->def->name, g, msg);
            sg->failed = true;
            break;
        }
        sg->phase = out.phase;
        sg->done = out.done;
        sg->finished = out.n_finished;
        sg->last_finished = finished;
        sg->planned = true;
        if (out.n_new == 0 || out.first_new != n || n + out.n_new > budget)
            break;
        bool cut = false;
        for (unsigned k = 0; k < out.n_new && !cut; k++) {
            size_t i = base + n + k;
            if (c->cancelled && c->jobs[i] == NULL) {
                cut = true; /* a cancelled search chooses only the slots that have their jobs (its status) */
                break;
            }
            sg->n_chosen = n + k + 1; /* before release: a tie sees the slot chosen */
            release(s, c, i, out.x[k]);
            log_msg(LOG_LEVEL_INFO, "campaign=%s: group %zu slot %u chosen at %s = %.17g", c->def->name, g, n + k + 1,
                    c->def->search.key, ss->x[i]);
        }
        if (cut)
            break;
    }
    size_t finished = 0;
    unsigned n = group_slots(c, g, slots, &finished);
    sg->summary_ok = dust_search_posterior(&ss->spec, slots, n, &sg->sum, NULL, msg, sizeof msg) == DUST_SEARCH_OK;
    free(slots);
}

bool search_advance(server *s, campaign *c, bool recreate)
{
    search_state *ss = c->search;
    if (ss == NULL || s->stopping)
        return false;
    size_t planned = 0;
    for (size_t g = 0; g < c->def->n_points; g++) {
        search_group *sg = &ss->groups[g];
        if (sg->failed)
            continue;
        size_t base = g * c->def->runs_per_point, finished = 0;
        for (unsigned k = 0; k < sg->n_chosen; k++) {
            if (recreate && !c->cancelled && c->jobs[base + k] == NULL && !ss->bad[base + k])
                release(s, c, base + k, ss->x[base + k]); /* its folder could not be written: again */
            finished += slot_state(c, base + k) != DUST_SEARCH_PENDING;
        }
        if (sg->planned && finished == sg->last_finished)
            continue;
        if (planned == SEARCH_GROUPS_PER_TURN)
            return true; /* the rest at the next turn of the loop */
        advance_group(s, c, g);
        planned++;
    }
    return false;
}
