/*
 * search_next.c -- `dustdemd campaign next` (search_next.h): one round of a
 * threshold search from the folders of its runs.
 *
 * Order: read everything (campaign, every slot's scene.json, result.json,
 * void marker) and check it against the campaign; plan every group
 * (dust_search_plan on the slots' states, the spec of report_search_spec,
 * so a server, this command and the report see the same search); build
 * every new slot's scene; only then write (each file atomically).
 */
#define _POSIX_C_SOURCE 200809L

#include "search_next.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "checkpoint.h"
#include "exit_status.h"
#include "files.h"
#include "json.h"
#include "report_search.h"
#include "search.h"

#define CAMPAIGN_FILE "campaign.json"

static bool exists(const char *dir, const char *id, const char *name)
{
    char *d = files_join(dir, id);
    char *p = d != NULL ? files_join(d, name) : NULL;
    struct stat sb;
    bool r = p != NULL && stat(p, &sb) == 0;
    free(p);
    free(d);
    return r;
}

const char *campaign_search_slot_state(const proto_campaign *c, const char *dir, size_t run)
{
    const char *id = c->runs[run].id;
    if (exists(dir, id, "result.json"))
        return "done";
    if (exists(dir, id, "void"))
        return "cancelled";
    if (!exists(dir, id, "scene.json"))
        return "unchosen";
    char *rdir = files_join(dir, id);
    ckpt_entry *list = NULL;
    size_t n = 0;
    char err[300];
    bool started = rdir != NULL && ckpt_list(rdir, &list, &n, err, sizeof err) == 0 && n > 0;
    free(list);
    free(rdir);
    return started ? "started" : "pending";
}

/* The scene.json text of a slot at x: its exact scene, indented, with a newline (as expand writes). */
static char *slot_scene_text(const proto_campaign *c, size_t run, double x, char *err, size_t errlen)
{
    proto_campaign_run r;
    if (proto_campaign_slot(c, run, x, &r, err, errlen) != DUST_OK)
        return NULL;
    char perr[200];
    cJSON *o = proto_json_parse_document(r.scene_json, strlen(r.scene_json), "scene", perr, sizeof perr);
    char *t = o != NULL ? proto_json_file_text(o) : NULL;
    cJSON_Delete(o);
    proto_campaign_run_clear(&r);
    if (t == NULL)
        snprintf(err, errlen, "out of memory");
    return t;
}

/* Reads a file of dir/id/name (NULL when absent; *rc set on error). */
static char *read_in(const char *dir, const char *id, const char *name, size_t *len, int *rc, char *err,
                     size_t errlen)
{
    *len = 0;
    if (!exists(dir, id, name))
        return NULL;
    char *d = files_join(dir, id);
    char *p = d != NULL ? files_join(d, name) : NULL;
    char *text = NULL;
    if (p == NULL || files_read_all(p, 64u << 20, &text, len, err, errlen) != 0) {
        *rc = DUSTDEMD_EXIT_SYSTEM;
        text = NULL;
    }
    free(p);
    free(d);
    return text;
}

typedef struct slot_in {
    dust_search_slot s;
    const char *where;   /* the folder holding its scene.json (runs or out) */
} slot_in;

/* Reads slot i: its scene (chosen?), result or void marker; checks both
 * against the campaign.  0 or an exit status (message printed). */
static int read_slot(const proto_campaign *c, size_t i, const char *runs, const char *out, slot_in *si)
{
    const char *id = c->runs[i].id;
    char err[2048];
    int rc = DUSTDEMD_EXIT_OK;
    si->s.state = DUST_SEARCH_UNCHOSEN;
    si->s.x = NAN;
    si->where = NULL;
    const char *dirs[2] = {runs, out};
    for (int d = 0; d < 2 && si->where == NULL; d++) {
        if (d == 1 && strcmp(runs, out) == 0)
            break;
        size_t len = 0;
        char *text = read_in(dirs[d], id, "scene.json", &len, &rc, err, sizeof err);
        if (rc != DUSTDEMD_EXIT_OK) {
            fprintf(stderr, "dustdemd campaign next: %s\n", err);
            return rc;
        }
        if (text == NULL)
            continue;
        char perr[300];
        cJSON *o = proto_json_parse_document(text, len, "scene", perr, sizeof perr);
        double x = NAN;
        bool ok = o != NULL && report_search_scene_x(c, o, &x);
        cJSON_Delete(o);
        char *want = ok ? slot_scene_text(c, i, x, err, sizeof err) : NULL;
        if (!ok || want == NULL || strlen(want) != len || memcmp(want, text, len) != 0) {
            fprintf(stderr,
                    "dustdemd campaign next: %s/%s/scene.json is not the scene of search slot %s%s%s; nothing was "
                    "written\n",
                    dirs[d], id, id, ok ? "" : " (no number at ", ok ? "" : c->search.key);
            if (!ok)
                fprintf(stderr, "  (%s)\n", o == NULL ? perr : "the search key is missing");
            free(want);
            free(text);
            return DUSTDEMD_EXIT_USAGE;
        }
        free(want);
        free(text);
        si->s.x = x;
        si->s.state = DUST_SEARCH_PENDING;
        si->where = dirs[d];
    }
    /* finished? (a result or a void marker, in either folder) */
    for (int d = 0; d < 2; d++) {
        if (d == 1 && strcmp(runs, out) == 0)
            break;
        size_t len = 0;
        char *text = read_in(dirs[d], id, "result.json", &len, &rc, err, sizeof err);
        if (rc != DUSTDEMD_EXIT_OK) {
            fprintf(stderr, "dustdemd campaign next: %s\n", err);
            return rc;
        }
        if (text != NULL) {
            double x;
            dust_search_state st;
            char outcome[16];
            report_status rs = report_search_result(c, i, text, len, &x, &st, outcome, err, sizeof err);
            free(text);
            if (rs != REPORT_OK) {
                fprintf(stderr, "dustdemd campaign next: %s/%s/result.json: %s; nothing was written\n", dirs[d], id,
                        err);
                return rs == REPORT_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
            }
            if (si->where != NULL && x != si->s.x) {
                fprintf(stderr,
                        "dustdemd campaign next: %s/%s: the result is at %s = %.17g, its scene.json at %.17g; "
                        "nothing was written\n",
                        dirs[d], id, c->search.key, x, si->s.x);
                return DUSTDEMD_EXIT_USAGE;
            }
            si->s.x = x;
            si->s.state = st;
            if (si->where == NULL)
                si->where = dirs[d];
            return DUSTDEMD_EXIT_OK;
        }
    }
    if (si->where != NULL && (exists(runs, id, "void") || exists(out, id, "void")))
        si->s.state = DUST_SEARCH_VOID;
    return DUSTDEMD_EXIT_OK;
}

static int same_campaign_file(const proto_campaign *c, const char *dir)
{
    char *cpath = files_join(dir, CAMPAIGN_FILE);
    struct stat sb;
    int rc = DUSTDEMD_EXIT_OK;
    if (cpath != NULL && stat(cpath, &sb) == 0) {
        char *have = NULL, err[2048];
        size_t hlen = 0;
        proto_campaign *old = NULL;
        if (files_read_all(cpath, PROTO_CAMPAIGN_MAX_BYTES, &have, &hlen, err, sizeof err) != 0 ||
            proto_campaign_parse(have, hlen, &old, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "dustdemd campaign next: %s holds a campaign.json that does not read (%s)\n", dir, err);
            rc = DUSTDEMD_EXIT_USAGE;
        } else if (strcmp(old->text, c->text) != 0) {
            fprintf(stderr, "dustdemd campaign next: %s holds another campaign ('%s'); choose another folder\n", dir,
                    old->name);
            rc = DUSTDEMD_EXIT_USAGE;
        }
        proto_campaign_destroy(&old);
        free(have);
    }
    free(cpath);
    return rc;
}

int campaign_search_next(const char *file, const char *runs, const char *out)
{
    if (out == NULL)
        out = runs;
    char err[2048];
    char *text = NULL;
    size_t len = 0;
    if (files_read_all(file, PROTO_CAMPAIGN_MAX_BYTES, &text, &len, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd campaign next: %s\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    proto_campaign *c = NULL;
    dust_status ps = proto_campaign_parse(text, len, &c, err, sizeof err);
    if (ps != DUST_OK) {
        fprintf(stderr, "dustdemd campaign next: %s: %s\n", file, err);
        free(text);
        return ps == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
    }
    int rc = DUSTDEMD_EXIT_OK;
    if (!c->search.on) {
        fprintf(stderr, "dustdemd campaign next: %s is not a threshold search (no \"search\" block); a grid "
                        "campaign is expanded whole: dustdemd campaign expand\n",
                file);
        rc = DUSTDEMD_EXIT_USAGE;
    }
    if (rc == DUSTDEMD_EXIT_OK)
        rc = same_campaign_file(c, runs);
    if (rc == DUSTDEMD_EXIT_OK && strcmp(runs, out) != 0)
        rc = same_campaign_file(c, out);
    const size_t budget = c->search.budget, np = c->n_points;
    slot_in *si = calloc(c->n_runs + 1, sizeof *si);
    dust_search_slot *sl = calloc(budget + 1, sizeof *sl);
    dust_search_plan_out *plans = calloc(np + 1, sizeof *plans);
    char **scenes = calloc(c->n_runs + 1, sizeof *scenes);  /* the new scenes, by run index */
    if (rc == DUSTDEMD_EXIT_OK && (si == NULL || sl == NULL || plans == NULL || scenes == NULL)) {
        fprintf(stderr, "dustdemd campaign next: out of memory\n");
        rc = DUSTDEMD_EXIT_SYSTEM;
    }
    /* 1. read and check */
    for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++)
        rc = read_slot(c, i, runs, out, &si[i]);
    for (size_t p = 0; rc == DUSTDEMD_EXIT_OK && p < np; p++)
        for (size_t k = 1; k < budget; k++)
            if (si[p * budget + k].s.state != DUST_SEARCH_UNCHOSEN &&
                si[p * budget + k - 1].s.state == DUST_SEARCH_UNCHOSEN) {
                fprintf(stderr,
                        "dustdemd campaign next: slot %s has a scene or result but slot %s has none (slots are "
                        "chosen in order); nothing was written\n",
                        c->runs[p * budget + k].id, c->runs[p * budget + k - 1].id);
                rc = DUSTDEMD_EXIT_USAGE;
                break;
            }
    /* 2. plan and build */
    size_t n_new = 0, n_done = 0;
    dust_search_summary *sums = calloc(np + 1, sizeof *sums);
    if (rc == DUSTDEMD_EXIT_OK && sums == NULL)
        rc = DUSTDEMD_EXIT_SYSTEM;
    for (size_t p = 0; rc == DUSTDEMD_EXIT_OK && p < np; p++) {
        dust_search_spec spec;
        report_search_cost cost;
        report_search_spec(c, p, &cost, &spec);
        for (size_t k = 0; k < budget; k++)
            sl[k] = si[p * budget + k].s;
        char msg[600];
        dust_search_status ss = dust_search_plan(&spec, sl, budget, &plans[p], msg, sizeof msg);
        if (ss == DUST_SEARCH_OK)
            ss = dust_search_posterior(&spec, sl, budget, &sums[p], NULL, msg, sizeof msg);
        if (ss != DUST_SEARCH_OK) {
            fprintf(stderr, "dustdemd campaign next: group p%zu: %s\n", p, msg);
            rc = ss == DUST_SEARCH_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
            break;
        }
        for (unsigned j = 0; j < plans[p].n_new && rc == DUSTDEMD_EXIT_OK; j++) {
            size_t i = p * budget + plans[p].first_new + j;
            if ((scenes[i] = slot_scene_text(c, i, plans[p].x[j], err, sizeof err)) == NULL) {
                fprintf(stderr, "dustdemd campaign next: slot %s: %s\n", c->runs[i].id, err);
                rc = DUSTDEMD_EXIT_USAGE;
            }
            n_new++;
        }
        n_done += plans[p].done;
    }
    /* 3. write */
    if (rc == DUSTDEMD_EXIT_OK && (files_mkdir_p(out, err, sizeof err) != 0 ||
                                   files_write_atomic(out, CAMPAIGN_FILE, text, len, err, sizeof err) != 0)) {
        fprintf(stderr, "dustdemd campaign next: %s\n", err);
        rc = DUSTDEMD_EXIT_SYSTEM;
    }
    size_t cap = 1;
    for (size_t i = 0; i < c->n_runs; i++)
        cap += strlen(c->runs[i].id) + 1;
    char *next = malloc(cap), *all = malloc(cap);
    size_t nn = 0, na = 0;
    if (rc == DUSTDEMD_EXIT_OK && (next == NULL || all == NULL))
        rc = DUSTDEMD_EXIT_SYSTEM;
    for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++) {
        if (scenes[i] != NULL) {
            char *rdir = files_join(out, c->runs[i].id);
            if (rdir == NULL || files_mkdir_p(rdir, err, sizeof err) != 0 ||
                files_write_atomic(rdir, "scene.json", scenes[i], strlen(scenes[i]), err, sizeof err) != 0) {
                fprintf(stderr, "dustdemd campaign next: %s\n", rdir != NULL ? err : "out of memory");
                rc = DUSTDEMD_EXIT_SYSTEM;
            }
            free(rdir);
            nn += (size_t)snprintf(next + nn, cap - nn, "%s\n", c->runs[i].id);
        }
        if (scenes[i] != NULL || si[i].s.state != DUST_SEARCH_UNCHOSEN)
            na += (size_t)snprintf(all + na, cap - na, "%s\n", c->runs[i].id);
    }
    if (rc == DUSTDEMD_EXIT_OK && (files_write_atomic(out, "next.txt", next, nn, err, sizeof err) != 0 ||
                                   files_write_atomic(out, "runs.txt", all, na, err, sizeof err) != 0)) {
        fprintf(stderr, "dustdemd campaign next: %s\n", err);
        rc = DUSTDEMD_EXIT_SYSTEM;
    }
    /* 4. say what happened */
    if (rc == DUSTDEMD_EXIT_OK) {
        size_t waiting = 0;
        for (size_t p = 0; p < np; p++) {
            const dust_search_plan_out *o = &plans[p];
            const dust_search_summary *s = &sums[p];
            char pt[300];
            printf("group p%zu (%s): %u runs, %u finished, x_c = %.4g +- %.2g (95 %% [%.4g, %.4g]), %s%s%s\n", p,
                   proto_campaign_point_text(c, p, pt, sizeof pt), o->n_chosen, o->n_finished, s->mean, s->sd,
                   s->ci95[0], s->ci95[1], o->phase == DUST_SEARCH_SEARCHING ? "searching" : "stopped (",
                   o->phase == DUST_SEARCH_SEARCHING ? "" : dust_search_phase_name(o->phase),
                   o->phase == DUST_SEARCH_SEARCHING ? "" : o->done ? "), done" : "), runs in flight");
            for (unsigned j = 0; j < o->n_new; j++)
                printf("  new %s: %s = %.17g\n", c->runs[p * budget + o->first_new + j].id, c->search.key, o->x[j]);
            waiting += o->n_chosen - o->n_finished - o->n_new;
        }
        if (n_done == np) {
            printf("campaign %s: search done (every group stopped, every run finished); the report: dustdemd "
                   "campaign report %s --out REPORT\n",
                   c->name, out);
        } else if (n_new > 0) {
            printf("campaign %s: %zu new runs in %s (ids: %s/next.txt)\n", c->name, n_new, out, out);
            printf("run each: dustdemd run %s/<id>/scene.json --out %s/<id> --resume-or-start\n", out, out);
            printf("then again: dustdemd campaign next %s --runs %s%s%s\n", file, runs, strcmp(runs, out) ? " --out " : "",
                   strcmp(runs, out) ? out : "");
        } else {
            printf("campaign %s: nothing new: waiting for %zu runs to finish (or to be given up: touch "
                   "%s/<id>/void)\n",
                   c->name, waiting, runs);
        }
    }
    for (size_t i = 0; scenes != NULL && i < c->n_runs; i++)
        free(scenes[i]);
    free(scenes);
    free(next);
    free(all);
    free(sums);
    free(si);
    free(sl);
    free(plans);
    free(text);
    proto_campaign_destroy(&c);
    return rc;
}
