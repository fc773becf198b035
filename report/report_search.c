/*
 * report_search.c -- threshold-search campaigns in libdustreport
 * (report_search.h): the group spec, one slot's result, and the report.
 *
 * The report reads as report.c's pipeline: read every finished slot's
 * result (its x from its scene, checked against the slot's scene at that
 * x), the posterior of each group (search/search.h), the tables, the
 * figures' data and script, gnuplot, report.md.  The text helpers are
 * report.c's, repeated here (static there).
 */
#define _GNU_SOURCE /* realpath, posix_spawn */

#include "report_search.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "json.h"
#include "report_util.h"
#include "watch.h"
#include "scene.h"

#define CURVE_POINTS 121 /* x values of each group's figure */
#define POOLED_POINTS 60

/* ---------------------------------------------------------------- spec */

static double group_cost(double x, void *ctx)
{
    const report_search_cost *k = ctx;
    return proto_campaign_search_cost(k->c, k->point, x);
}

void report_search_spec(const proto_campaign *c, size_t point, report_search_cost *ctx, dust_search_spec *spec)
{
    dust_search_spec_init(spec);
    spec->lo = c->search.lo;
    spec->hi = c->search.hi;
    spec->target = c->search.target;
    spec->budget = (unsigned)c->search.budget;
    spec->batch = (unsigned)c->search.batch;
    spec->precision = c->search.precision;
    spec->min_runs = (unsigned)c->search.min_runs;
    if (ctx != NULL) {
        ctx->c = c;
        ctx->point = point;
        spec->cost = group_cost;
        spec->cost_ctx = ctx;
    }
}

/* ---------------------------------------------------------------- runs */

bool report_search_scene_x(const proto_campaign *c, const void *scene_cjson, double *x)
{
    const cJSON *o = scene_cjson;
    char part[PROTO_CAMPAIGN_PATH_MAX + 1];
    const char *p = c->search.key;
    while (o != NULL && *p) {
        size_t n = strcspn(p, ".");
        if (n > PROTO_CAMPAIGN_PATH_MAX)
            return false;
        memcpy(part, p, n);
        part[n] = '\0';
        o = cJSON_IsObject(o) ? cJSON_GetObjectItemCaseSensitive(o, part) : NULL;
        p += n + (p[n] == '.');
    }
    if (!cJSON_IsNumber(o) || !isfinite(o->valuedouble))
        return false;
    *x = o->valuedouble;
    return true;
}

typedef struct slot_data {
    bool chosen, finished;
    dust_search_state state;
    double x;
    bool have_numbers;
    int64_t n_total, n_target, n_largest, steps;
    double f_gro, time, wall;
    char outcome[16];
} slot_data;

static report_status read_slot(const proto_campaign *c, size_t run, const char *json, size_t len, slot_data *d,
                               char *err, size_t errlen)
{
    const proto_campaign_run *r = &c->runs[run];
    char perr[300];
    cJSON *doc = proto_json_parse_document(json, len, "result", perr, sizeof perr);
    if (doc == NULL)
        return report_fail(err, errlen, REPORT_EINVAL, "run %s: %s", r->id, perr);
    report_status st = REPORT_OK;
    const cJSON *oc = cJSON_GetObjectItemCaseSensitive(doc, "outcome");
    const cJSON *scene = cJSON_GetObjectItemCaseSensitive(doc, "scene");
    int64_t n_proj = 0;
    if (!report_json_int(doc, "n_total", &d->n_total) || !report_json_int(doc, "n_target", &d->n_target) ||
        !report_json_int(doc, "n_projectile", &n_proj) || !report_json_int(doc, "n_largest", &d->n_largest) ||
        !report_json_int(doc, "steps", &d->steps) || !report_json_num(doc, "f_gro", &d->f_gro, true) ||
        !report_json_num(doc, "time", &d->time, false) || !report_json_num(doc, "wall_seconds", &d->wall, false) ||
        !cJSON_IsString(oc) || strlen(oc->valuestring) >= sizeof d->outcome) {
        st = report_fail(err, errlen, REPORT_EINVAL,
                  "run %s: its result.json lacks a field of a result (n_total, n_target, n_projectile, n_largest, "
                  "steps, f_gro, time, wall_seconds, outcome)",
                  r->id);
    } else if (!report_search_scene_x(c, scene, &d->x)) {
        st = report_fail(err, errlen, REPORT_EINVAL, "run %s: its result's scene has no number at %s", r->id, c->search.key);
    } else {
        snprintf(d->outcome, sizeof d->outcome, "%s", oc->valuestring);
        proto_campaign_run slot;
        char serr[600];
        if (proto_campaign_slot(c, run, d->x, &slot, serr, sizeof serr) != DUST_OK) {
            st = report_fail(err, errlen, REPORT_EINVAL, "run %s: its result is at %s = %.17g, which is no slot of it: %s",
                      r->id, c->search.key, d->x, serr);
        } else {
            bool same;
            st = report_scene_is(scene, &slot.resolved, &same, err, errlen);
            if (st == REPORT_OK && (!same || slot.x != d->x))
                st = report_fail(err, errlen, REPORT_EINVAL,
                                 "run %s: its result.json is the result of another scene than the slot's at %s = %.17g "
                                 "(seed, group or x differ); it was not written for this campaign",
                                 r->id, c->search.key, d->x);
            proto_campaign_run_clear(&slot);
        }
    }
    if (st == REPORT_OK) {
        int v = proto_campaign_search_outcome(c, d->outcome);
        d->state = v == 1 ? DUST_SEARCH_SUCCESS : v == 0 ? DUST_SEARCH_FAILURE : DUST_SEARCH_VOID;
        d->have_numbers = true;
        d->chosen = d->finished = true;
    }
    cJSON_Delete(doc);
    return st;
}

report_status report_search_result(const proto_campaign *c, size_t run, const char *json, size_t len, double *x,
                                   dust_search_state *state, char outcome[16], char *err, size_t errlen)
{
    if (!c->search.on || run >= c->n_runs || json == NULL)
        return report_fail(err, errlen, REPORT_EINVAL, "not a result of a search slot");
    slot_data d;
    memset(&d, 0, sizeof d);
    report_status st = read_slot(c, run, json, len, &d, err, errlen);
    if (st == REPORT_OK) {
        *x = d.x;
        *state = d.state;
        memcpy(outcome, d.outcome, sizeof d.outcome);
    }
    return st;
}

/* -------------------------------------------------------------- report */

typedef struct sgroup {
    size_t point;
    size_t chosen, outcomes, voids, unfinished, successes;
    dust_search_summary sum;
    double *marginal;     /* n_xc */
    double cx[CURVE_POINTS], cm[CURVE_POINTS], clo[CURVE_POINTS], chi[CURVE_POINTS];
    bool reached;
} sgroup;

static bool state_is(const char *s, const char *what) { return s != NULL && strcmp(s, what) == 0; }

static const char *group_name(const proto_campaign *c, size_t p, char *buf, size_t cap)
{
    (void)c;
    snprintf(buf, cap, "p%zu", p);
    return buf;
}

static const char *key_label(const proto_campaign *c, char *buf, size_t cap)
{
    proto_campaign_key k;
    memset(&k, 0, sizeof k);
    snprintf(k.path, sizeof k.path, "%s", c->search.key);
    k.info = c->search.info;
    return report_key_label(&k, true, buf, cap);
}

/* The group key of threshold.png: the one numeric varied key, else none (-1). */
static int threshold_key(const proto_campaign *c)
{
    if (c->n_keys != 1)
        return -1;
    for (size_t v = 0; v < c->keys[0].n_values; v++)
        if (isnan(c->keys[0].numbers[v]))
            return -1;
    return 0;
}

static void success_names(const proto_campaign *c, char *buf, size_t cap)
{
    static const char *const names[] = {"sticking", "bouncing", "fragmentation"};
    buf[0] = '\0';
    size_t n = 0;
    for (unsigned o = 0; o < 3; o++)
        if (c->search.success & (1u << o))
            n += (size_t)snprintf(buf + n, n < cap ? cap - n : 0, "%s%s", n ? ", " : "", names[o]);
}

report_status report_search_write(const proto_campaign *c, const report_run *runs, const char *out_dir,
                                  const report_options *o, char *err, size_t errlen)
{
    report_options def = report_options_default();
    if (o == NULL)
        o = &def;
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    if (!c->search.on)
        return report_fail(err, errlen, REPORT_EINVAL, "campaign %s is not a threshold search", c->name);
    const size_t budget = c->search.budget, np = c->n_points;
    slot_data *sd = calloc(c->n_runs + 1, sizeof *sd);
    sgroup *gr = calloc(np + 1, sizeof *gr);
    dust_search_slot *sl = calloc(budget + 1, sizeof *sl);
    if (sd == NULL || gr == NULL || sl == NULL) {
        free(sd), free(gr), free(sl);
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory");
    }
    report_status st = REPORT_OK;
    size_t finished = 0;
    /* 1. read */
    for (size_t i = 0; st == REPORT_OK && i < c->n_runs; i++) {
        slot_data *d = &sd[i];
        d->x = d->f_gro = d->time = d->wall = NAN;
        const char *s = runs[i].state;
        if (runs[i].result_json != NULL) {
            st = read_slot(c, i, runs[i].result_json, runs[i].result_len, d, err, errlen);
            finished += st == REPORT_OK;
        } else if (state_is(s, "failed") || state_is(s, "cancelled")) {
            d->chosen = d->finished = true;
            d->state = DUST_SEARCH_VOID;
        } else if (s == NULL || s[0] == '\0' || state_is(s, "unchosen")) {
            d->state = DUST_SEARCH_UNCHOSEN;
        } else {
            d->chosen = true;
            d->state = DUST_SEARCH_PENDING;
        }
    }
    /* 2. the groups' posteriors */
    char msg[600];
    for (size_t p = 0; st == REPORT_OK && p < np; p++) {
        sgroup *g = &gr[p];
        g->point = p;
        dust_search_spec spec;
        report_search_spec(c, p, NULL, &spec);
        size_t n = 0;
        for (size_t k = 0; k < budget; k++) {
            const slot_data *d = &sd[p * budget + k];
            g->chosen += d->chosen;
            if (d->state == DUST_SEARCH_SUCCESS || d->state == DUST_SEARCH_FAILURE) {
                g->outcomes++;
                g->successes += d->state == DUST_SEARCH_SUCCESS;
                sl[n++] = (dust_search_slot){d->x, d->state};
            } else if (d->state == DUST_SEARCH_VOID) {
                g->voids++;
            } else if (d->state == DUST_SEARCH_PENDING) {
                g->unfinished++;
            }
        }
        g->marginal = malloc(spec.n_xc * sizeof *g->marginal);
        if (g->marginal == NULL) {
            st = report_fail(err, errlen, REPORT_ENOMEM, "out of memory");
            break;
        }
        for (size_t i = 0; i < CURVE_POINTS; i++)
            g->cx[i] = spec.lo + (spec.hi - spec.lo) * (double)i / (CURVE_POINTS - 1);
        dust_search_status ss = dust_search_posterior(&spec, sl, n, &g->sum, g->marginal, msg, sizeof msg);
        if (ss == DUST_SEARCH_OK)
            ss = dust_search_curve(&spec, sl, n, g->cx, CURVE_POINTS, 0.95, g->cm, g->clo, g->chi, msg, sizeof msg);
        if (ss != DUST_SEARCH_OK)
            st = report_fail(err, errlen, ss == DUST_SEARCH_ENOMEM ? REPORT_ENOMEM : REPORT_EINVAL, "group p%zu: %s", p, msg);
        g->reached = g->sum.sd <= spec.precision;
    }
    bool pooled_ok = false;
    dust_search_pooled_out po;
    memset(&po, 0, sizeof po);
    int tkey = threshold_key(c);
    char pooled_note[800] = "";
    if (st == REPORT_OK && c->search.pooled) {
        double *gv = malloc(np * sizeof *gv);
        const double **mg = malloc(np * sizeof *mg);
        if (gv == NULL || mg == NULL) {
            st = report_fail(err, errlen, REPORT_ENOMEM, "out of memory");
        } else {
            size_t ng = 0;
            for (size_t p = 0; p < np; p++)
                if (gr[p].outcomes > 0 && tkey == 0) {
                    gv[ng] = proto_campaign_number(c, p, 0);
                    mg[ng++] = gr[p].marginal;
                }
            dust_search_spec spec;
            report_search_spec(c, 0, NULL, &spec);
            if (dust_search_pooled(&spec, ng, gv, (const double *const *)mg, &po, msg, sizeof msg) == DUST_SEARCH_OK)
                pooled_ok = true;
            else
                snprintf(pooled_note, sizeof pooled_note, "no pooled fit: %s (groups with outcomes: %zu)", msg, ng);
        }
        free(gv);
        free(mg);
    }

    /* 3. tables and figures' data */
    char absdir[PATH_MAX];
    if (st == REPORT_OK && report_mkdir_p(out_dir) != 0)
        st = report_fail(err, errlen, REPORT_EIO, "cannot create %s: %s", out_dir, strerror(errno));
    if (st == REPORT_OK && realpath(out_dir, absdir) == NULL)
        st = report_fail(err, errlen, REPORT_EIO, "cannot resolve %s: %s", out_dir, strerror(errno));
    sbuf rc = {0}, tc = {0}, pc = {0}, gp = {0}, md = {0}, td = {0}, pd = {0};
    sbuf *cd = calloc(np + 1, sizeof *cd), *rd = calloc(np + 1, sizeof *rd);
    char **pngs = calloc(np + 2, sizeof *pngs);
    if (st == REPORT_OK && (cd == NULL || rd == NULL || pngs == NULL))
        st = report_fail(err, errlen, REPORT_ENOMEM, "out of memory");
    char t[256], a1[40], a2[40], a3[40], a4[40], a5[40], a6[40];
    if (st == REPORT_OK) {
        /* runs.csv */
        report_sb_printf(&rc, "job,point,");
        for (size_t k = 0; k < c->n_keys; k++)
            report_csv_field(&rc, c->keys[k].path, false);
        report_csv_field(&rc, c->search.key, false);
        report_sb_printf(&rc, "run,seed,state,n_total,n_target,n_largest,f_gro,outcome,success,steps,time,wall_seconds\n");
        for (size_t i = 0; i < c->n_runs; i++) {
            const proto_campaign_run *r = &c->runs[i];
            const slot_data *d = &sd[i];
            report_sb_printf(&rc, "%s,%zu,", r->id, r->point);
            for (size_t k = 0; k < c->n_keys; k++)
                report_csv_field(&rc, report_value_text(c, r->point, k, t, sizeof t), false);
            report_sb_printf(&rc, "%s,%u,%" PRIu64 ",", report_num(a1, sizeof a1, d->x), r->run, r->seed);
            report_csv_field(&rc, runs[i].state != NULL ? runs[i].state : "", false);
            if (d->have_numbers)
                report_sb_printf(&rc, "%" PRId64 ",%" PRId64 ",%" PRId64 ",%s,%s,%s,%" PRId64 ",%s,%s\n", d->n_total,
                          d->n_target, d->n_largest, report_num(a2, sizeof a2, d->f_gro), d->outcome,
                          d->state == DUST_SEARCH_SUCCESS ? "1" : d->state == DUST_SEARCH_FAILURE ? "0" : "",
                          d->steps, report_num(a3, sizeof a3, d->time), report_num(a4, sizeof a4, d->wall));
            else
                report_sb_printf(&rc, ",,,,,,,,\n");
        }
        /* threshold.csv */
        report_sb_printf(&tc, "group,point,");
        for (size_t k = 0; k < c->n_keys; k++)
            report_csv_field(&tc, c->keys[k].path, false);
        report_sb_printf(&tc, "x_c,sd,median,ci68_lo,ci68_hi,ci95_lo,ci95_hi,sigma,sigma_lo,sigma_hi,p_falling,runs_used,"
                       "outcomes,successes,void,unfinished,precision,precision_reached,p_edge_lo,p_edge_hi\n");
        for (size_t p = 0; p < np; p++) {
            const sgroup *g = &gr[p];
            const dust_search_summary *s = &g->sum;
            report_sb_printf(&tc, "%s,%zu,", group_name(c, p, t, sizeof t), p);
            for (size_t k = 0; k < c->n_keys; k++)
                report_csv_field(&tc, report_value_text(c, p, k, t, sizeof t), false);
            report_sb_printf(&tc, "%s,%s,%s,", report_num(a1, sizeof a1, s->mean), report_num(a2, sizeof a2, s->sd),
                      report_num(a3, sizeof a3, s->median));
            report_sb_printf(&tc, "%s,%s,%s,%s,", report_num(a1, sizeof a1, s->ci68[0]), report_num(a2, sizeof a2, s->ci68[1]),
                      report_num(a3, sizeof a3, s->ci95[0]), report_num(a4, sizeof a4, s->ci95[1]));
            report_sb_printf(&tc, "%s,%s,%s,%s,", report_num(a1, sizeof a1, s->sigma_mean), report_num(a2, sizeof a2, s->sigma_ci68[0]),
                      report_num(a3, sizeof a3, s->sigma_ci68[1]), report_num(a4, sizeof a4, s->p_falling));
            report_sb_printf(&tc, "%zu,%zu,%zu,%zu,%zu,%s,%d,%s,%s\n", g->chosen, g->outcomes, g->successes, g->voids,
                      g->unfinished, report_num(a1, sizeof a1, c->search.precision), g->reached ? 1 : 0,
                      report_num(a2, sizeof a2, s->p_edge_lo), report_num(a3, sizeof a3, s->p_edge_hi));
        }
        if (pooled_ok) {
            report_sb_printf(&pc, "g_ref,a,a_sd,a_ci95_lo,a_ci95_hi,b,b_sd,b_ci68_lo,b_ci68_hi,b_ci95_lo,b_ci95_hi,"
                           "p_b_negative\n");
            report_sb_printf(&pc, "%s,%s,%s,%s,%s,", report_num(a1, sizeof a1, po.g_ref), report_num(a2, sizeof a2, po.a_mean),
                      report_num(a3, sizeof a3, po.a_sd), report_num(a4, sizeof a4, po.a_ci95[0]), report_num(a5, sizeof a5, po.a_ci95[1]));
            report_sb_printf(&pc, "%s,%s,%s,%s,%s,%s,%s\n", report_num(a1, sizeof a1, po.b_mean), report_num(a2, sizeof a2, po.b_sd),
                      report_num(a3, sizeof a3, po.b_ci68[0]), report_num(a4, sizeof a4, po.b_ci68[1]),
                      report_num(a5, sizeof a5, po.b_ci95[0]), report_num(a6, sizeof a6, po.b_ci95[1]),
                      report_num(t, sizeof t, po.p_b_negative));
        }
        /* figure data */
        for (size_t p = 0; p < np; p++) {
            const sgroup *g = &gr[p];
            report_sb_printf(&cd[p], "# x P_mean P_lo95 P_hi95\n");
            for (size_t i = 0; i < CURVE_POINTS; i++)
                report_sb_printf(&cd[p], "%s %s %s %s\n", report_num(a1, sizeof a1, g->cx[i]), report_num(a2, sizeof a2, g->cm[i]),
                          report_num(a3, sizeof a3, g->clo[i]), report_num(a4, sizeof a4, g->chi[i]));
            report_sb_printf(&rd[p], "# x outcome(1 success, 0 not) slot\n");
            for (size_t k = 0; k < budget; k++) {
                const slot_data *d = &sd[p * budget + k];
                if (d->state == DUST_SEARCH_SUCCESS || d->state == DUST_SEARCH_FAILURE)
                    report_sb_printf(&rd[p], "%s %d %zu\n", report_num(a1, sizeof a1, d->x), d->state == DUST_SEARCH_SUCCESS,
                              k + 1);
            }
            if (gr[p].outcomes == 0)
                report_sb_printf(&rd[p], "NaN NaN 0\n");
        }
        report_sb_printf(&td, "# g x_c ci68_lo ci68_hi ci95_lo ci95_hi (groups with outcomes)\n");
        for (size_t p = 0; p < np; p++) {
            const sgroup *g = &gr[p];
            if (g->outcomes == 0)
                continue;
            double gx = tkey == 0 ? proto_campaign_number(c, p, 0) : (double)p;
            report_sb_printf(&td, "%s %s %s %s ", report_num(a1, sizeof a1, gx), report_num(a2, sizeof a2, g->sum.mean),
                      report_num(a3, sizeof a3, g->sum.ci68[0]), report_num(a4, sizeof a4, g->sum.ci68[1]));
            report_sb_printf(&td, "%s %s\n", report_num(a1, sizeof a1, g->sum.ci95[0]), report_num(a2, sizeof a2, g->sum.ci95[1]));
        }
        if (pooled_ok) {
            double gmin = INFINITY, gmax = -INFINITY;
            for (size_t v = 0; v < c->keys[0].n_values; v++) {
                gmin = fmin(gmin, c->keys[0].numbers[v]);
                gmax = fmax(gmax, c->keys[0].numbers[v]);
            }
            report_sb_printf(&pd, "# g a+b*ln(g/g_ref)\n");
            for (int i = 0; i < POOLED_POINTS; i++) {
                double gx = gmin * pow(gmax / gmin, (double)i / (POOLED_POINTS - 1));
                report_sb_printf(&pd, "%s %s\n", report_num(a1, sizeof a1, gx),
                          report_num(a2, sizeof a2, po.a_mean + po.b_mean * log(gx / po.g_ref)));
            }
        }
        /* figures.gp */
        char xl[96], gl[96] = "group (point index)";
        key_label(c, xl, sizeof xl);
        if (tkey == 0) {
            proto_campaign_key k0 = c->keys[0];
            report_key_label(&k0, true, gl, sizeof gl);
        }
        report_sb_printf(&gp, "# figures of search campaign %s (written by libdustreport; run: gnuplot figures.gp)\n",
                  c->name);
        report_sb_printf(&gp, "set terminal pngcairo size 1000,680 noenhanced font 'sans,11'\n");
        report_sb_printf(&gp, "set datafile missing 'NaN'\nset grid\nset key outside center bottom vertical maxrows 3\n");
        size_t n_png = 0;
        for (size_t p = 0; p < np; p++) {
            const sgroup *g = &gr[p];
            char png[64], ctitle[160], pt[256];
            snprintf(png, sizeof png, "search_p%zu.png", p);
            pngs[n_png] = strdup(png);
            if (pngs[n_png] == NULL)
                rc.failed = true;
            n_png++;
            report_sb_printf(&gp, "unset object\nunset arrow\nset output ");
            report_gp_quote(&gp, png);
            snprintf(ctitle, sizeof ctitle, "%s group p%zu (%s)", c->name, p,
                     proto_campaign_point_text(c, p, pt, sizeof pt));
            report_sb_printf(&gp, "\nset title ");
            report_gp_quote(&gp, ctitle);
            report_sb_printf(&gp, "\nset xlabel ");
            report_gp_quote(&gp, xl);
            report_sb_printf(&gp, "\nset ylabel 'P(success)'\nset yrange [-0.05:1.05]\nset xrange [%s:%s]\n",
                      report_num(a1, sizeof a1, c->search.lo), report_num(a2, sizeof a2, c->search.hi));
            if (g->outcomes > 0) {
                report_sb_printf(&gp, "set object 1 rect from %s, graph 0 to %s, graph 1 behind fc rgb '#eeeeee' fs solid "
                               "noborder\n",
                          report_num(a1, sizeof a1, g->sum.ci95[0]), report_num(a2, sizeof a2, g->sum.ci95[1]));
                report_sb_printf(&gp, "set arrow 1 from %s, graph 0 to %s, graph 1 nohead lw 1.5 dt 2 lc rgb '#555555'\n",
                          report_num(a1, sizeof a1, g->sum.mean), report_num(a2, sizeof a2, g->sum.mean));
            }
            snprintf(ctitle, sizeof ctitle, "x_c = %.4g +- %.2g (runs: %zu)", g->sum.mean, g->sum.sd, g->outcomes);
            report_sb_printf(&gp, "plot 'search_p%zu.dat' using 1:3:4 with filledcurves lc rgb '#9ecae1' title "
                           "'95 %% band', \\\n     '' using 1:2 with lines lw 2 lc rgb '#08519c' title ",
                      p);
            report_gp_quote(&gp, ctitle);
            report_sb_printf(&gp, ", \\\n     'search_p%zu_runs.dat' using 1:2 with points pt 7 ps 1.3 lc rgb '#d62728' "
                           "title 'runs (1 = success)'\n",
                      p);
        }
        report_sb_printf(&gp, "unset object\nunset arrow\nset output 'threshold.png'\n");
        snprintf(t, sizeof t, "%s: threshold %s against %s", c->name, c->search.key,
                 tkey == 0 ? c->keys[0].path : "group");
        report_sb_printf(&gp, "set title ");
        report_gp_quote(&gp, t);
        report_sb_printf(&gp, "\nset xlabel ");
        report_gp_quote(&gp, gl);
        report_sb_printf(&gp, "\nset ylabel ");
        snprintf(t, sizeof t, "x_c of %s (68 %%, 95 %% intervals)", xl);
        report_gp_quote(&gp, t);
        report_sb_printf(&gp, "\nset autoscale x\nset offsets graph 0.05, graph 0.05, 0, 0\nset yrange [%s:%s]\n",
                  report_num(a1, sizeof a1, c->search.lo), report_num(a2, sizeof a2, c->search.hi));
        report_sb_printf(&gp, "plot 'threshold.dat' using 1:2:5:6 with yerrorbars pt 7 ps 1.2 lw 1 lc rgb '#08519c' "
                       "title 'x_c, 95 %%', \\\n     '' using 1:2:3:4 with yerrorbars pt 7 ps 1.2 lw 3 lc rgb "
                       "'#08519c' title '68 %%'");
        if (pooled_ok) {
            snprintf(t, sizeof t, "pooled: x_c = %.4g %+.4g ln(g / %.4g), b in [%.3g, %.3g] (95 %%)", po.a_mean,
                     po.b_mean, po.g_ref, po.b_ci95[0], po.b_ci95[1]);
            report_sb_printf(&gp, ", \\\n     'pooled.dat' using 1:2 with lines lw 2 dt 2 lc rgb '#d62728' title ");
            report_gp_quote(&gp, t);
        }
        report_sb_printf(&gp, "\n");
        pngs[n_png] = strdup("threshold.png");
        if (pngs[n_png] == NULL)
            rc.failed = true;
        n_png++;

        /* write the tables */
        if ((st = report_write_file(absdir, "runs.csv", &rc, err, errlen)) == REPORT_OK &&
            (st = report_write_file(absdir, "threshold.csv", &tc, err, errlen)) == REPORT_OK &&
            (!pooled_ok || (st = report_write_file(absdir, "pooled.csv", &pc, err, errlen)) == REPORT_OK) &&
            (st = report_write_file(absdir, "threshold.dat", &td, err, errlen)) == REPORT_OK &&
            (!pooled_ok || (st = report_write_file(absdir, "pooled.dat", &pd, err, errlen)) == REPORT_OK) &&
            (st = report_write_file(absdir, "figures.gp", &gp, err, errlen)) == REPORT_OK) {
            for (size_t p = 0; st == REPORT_OK && p < np; p++) {
                char nm[64];
                snprintf(nm, sizeof nm, "search_p%zu.dat", p);
                st = report_write_file(absdir, nm, &cd[p], err, errlen);
                snprintf(nm, sizeof nm, "search_p%zu_runs.dat", p);
                if (st == REPORT_OK)
                    st = report_write_file(absdir, nm, &rd[p], err, errlen);
            }
        }
        if (st == REPORT_OK && !pooled_ok) { /* none from an earlier report of this folder */
            char stale[PATH_MAX + 16];
            snprintf(stale, sizeof stale, "%s/pooled.csv", absdir);
            unlink(stale);
            snprintf(stale, sizeof stale, "%s/pooled.dat", absdir);
            unlink(stale);
        }
        /* figures */
        report_status fig = REPORT_OK;
        char note[700] = "";
        bool drawn = false;
        if (st == REPORT_OK) {
            if (!o->figures)
                snprintf(note, sizeof note, "figures were not asked for.");
            else if (finished == 0)
                snprintf(note, sizeof note, "no run has finished yet.");
            else if ((fig = report_gnuplot_run(o->gnuplot != NULL ? o->gnuplot : "gnuplot", absdir, "figures.gp",
                                               (const char *const *)pngs, n_png, note, sizeof note)) == REPORT_OK)
                drawn = true;
        }
        /* report.md */
        if (st == REPORT_OK) {
            char sn[64];
            success_names(c, sn, sizeof sn);
            report_sb_printf(&md, "# Threshold search %s\n\n", c->name);
            if (c->description[0])
                report_sb_printf(&md, "%s\n\n", c->description);
            report_sb_printf(&md, "Search key `%s` over [%s, %s]; threshold x_c where P(success) = %s; success = %s; "
                           "budget %zu runs per group, %zu in flight, stop at sd(x_c) <= %s after at least %zu outcomes. "
                           "Model and chooser: docs/search.md (probit with a %.2g lapse, direction from the data, "
                           "grid posterior).\n\n",
                      c->search.key, report_num(a1, sizeof a1, c->search.lo), report_num(a2, sizeof a2, c->search.hi),
                      report_num(a3, sizeof a3, c->search.target), sn, c->search.budget, c->search.batch,
                      report_num(a4, sizeof a4, c->search.precision), c->search.min_runs, DUST_SEARCH_DEFAULT_LAPSE);
            report_sb_printf(&md, "%zu of %zu slots finished with a result.\n\n", finished, c->n_runs);
            report_sb_printf(&md, "## Thresholds\n\n| group | point | runs used | outcomes (successes) | void | unfinished | "
                           "x_c | sd | 68 %% interval | 95 %% interval | sigma | P(success below x_c) | "
                           "precision reached |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
            for (size_t p = 0; p < np; p++) {
                const sgroup *g = &gr[p];
                const dust_search_summary *s = &g->sum;
                char pt[256];
                report_sb_printf(&md, "| p%zu | %s | %zu | %zu (%zu) | %zu | %zu | %.4g | %.2g | [%.4g, %.4g] | "
                               "[%.4g, %.4g] | %.2g | %.2f | %s |\n",
                          p, proto_campaign_point_text(c, p, pt, sizeof pt), g->chosen, g->outcomes, g->successes,
                          g->voids, g->unfinished, s->mean, s->sd, s->ci68[0], s->ci68[1], s->ci95[0], s->ci95[1],
                          s->sigma_mean, s->p_falling, g->reached ? "yes" : "no");
            }
            for (size_t p = 0; p < np; p++)
                if (gr[p].outcomes > 0 && (gr[p].sum.p_edge_lo > 0.2 || gr[p].sum.p_edge_hi > 0.2))
                    report_sb_printf(&md, "\nGroup p%zu: %.0f %% of the posterior lies in the %s 5 %% of the range: the "
                                   "threshold may lie outside it.\n",
                              p, 100 * fmax(gr[p].sum.p_edge_lo, gr[p].sum.p_edge_hi),
                              gr[p].sum.p_edge_lo > gr[p].sum.p_edge_hi ? "lowest" : "highest");
            if (pooled_ok)
                report_sb_printf(&md, "\nPooled fit x_c = a + b ln(g / g_ref), g_ref = %.4g: a = %.4g +- %.2g, "
                               "b = %.4g +- %.2g, 68 %% [%.4g, %.4g], 95 %% [%.4g, %.4g]; P(b < 0) = %.3f.\n",
                          po.g_ref, po.a_mean, po.a_sd, po.b_mean, po.b_sd, po.b_ci68[0], po.b_ci68[1], po.b_ci95[0],
                          po.b_ci95[1], po.p_b_negative);
            else if (c->search.pooled)
                report_sb_printf(&md, "\nPooled fit asked for, %s.\n", pooled_note);
            report_sb_printf(&md, "\n## Runs\n");
            for (size_t p = 0; p < np; p++) {
                char pt[256];
                report_sb_printf(&md, "\n### Group p%zu (%s)\n\n| slot | job | %s | state | outcome |\n|---|---|---|---|---|\n",
                          p, proto_campaign_point_text(c, p, pt, sizeof pt), c->search.key);
                for (size_t k = 0; k < budget; k++) {
                    const slot_data *d = &sd[p * budget + k];
                    if (!d->chosen)
                        continue;
                    const char *state = runs[p * budget + k].state;
                    report_sb_printf(&md, "| %zu | %s | %s | %s | %s |\n", k + 1, c->runs[p * budget + k].id,
                              isnan(d->x) ? "" : report_num(a1, sizeof a1, d->x), state != NULL ? state : "",
                              d->have_numbers ? d->outcome : "");
                }
            }
            report_sb_printf(&md, "\n## Figures\n\n");
            if (drawn) {
                for (size_t p = 0; p < np; p++)
                    report_sb_printf(&md, "![group p%zu](search_p%zu.png)\n", p, p);
                report_sb_printf(&md, "![threshold](threshold.png)\n");
            } else {
                report_sb_printf(&md, "Not drawn: %s\n", note);
            }
            st = report_write_file(absdir, "report.md", &md, err, errlen);
            if (st == REPORT_OK && fig != REPORT_OK)
                st = report_fail(err, errlen, fig, "%s", note);
        }
    }
    free(rc.s), free(tc.s), free(pc.s), free(gp.s), free(md.s), free(td.s), free(pd.s);
    for (size_t p = 0; p < np; p++) {
        if (cd != NULL)
            free(cd[p].s);
        if (rd != NULL)
            free(rd[p].s);
        free(gr[p].marginal);
    }
    for (size_t i = 0; pngs != NULL && i < np + 2; i++)
        free(pngs[i]);
    free(pngs);
    free(cd), free(rd);
    free(sd), free(gr), free(sl);
    return st;
}
