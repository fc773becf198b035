/*
 * report.c -- the campaign report (files and statistics: report.h).
 *
 * report_write reads as the pipeline:
 *   read     every finished run's result.json: the numbers of runs.csv, and
 *            a check that its scene is the run's resolved scene (a result
 *            copied into the wrong folder must not enter the statistics);
 *   group    the points by the value of the group key (campaign.report);
 *   tables   runs.csv, summary.csv, then the figures' data and script;
 *   figures  gnuplot as a child process (argument vector, no shell);
 *   report   report.md, which says whether the figures were made.
 * Text is built in a growing buffer and every file is written to a
 * temporary name and renamed, so a reader never sees half a table.
 */
#define _GNU_SOURCE /* realpath, posix_spawn */

#include "report.h"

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
#include "report_search.h"
#include "scene.h"
#include "watch.h"

#define Z95 1.959963984540054 /* the 97.5 % quantile of the standard normal */

const char *report_strerror(report_status st)
{
    switch (st) {
    case REPORT_OK:
        return "ok";
    case REPORT_EINVAL:
        return "a result does not belong to its run";
    case REPORT_ENOMEM:
        return "out of memory";
    case REPORT_EIO:
        return "cannot write the report";
    case REPORT_ENOPLOT:
        return "the figures could not be drawn";
    }
    return "unknown status";
}

report_options report_options_default(void)
{
    report_options o;
    o.figures = true;
    o.gnuplot = "gnuplot";
    return o;
}

/* ---------------------------------------------------------- statistics */

void report_wilson(size_t k, size_t n, double z, double *lo, double *hi)
{
    double nn = (double)n, p = (double)k / nn, z2 = z * z;
    double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
    double half = z / (1 + z2 / nn) * sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
    *lo = centre - half < 0 ? 0 : centre - half;
    *hi = centre + half > 1 ? 1 : centre + half;
}

void report_stats_compute(const double *f_gro, const bool *sticking, size_t n, report_stats *out)
{
    memset(out, 0, sizeof *out);
    double sum = 0;
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        out->sticking += sticking[i];
        if (!isnan(f_gro[i])) {
            sum += f_gro[i];
            m++;
        }
    }
    out->n = n;
    out->mean = m > 0 ? sum / (double)m : NAN;
    out->se = NAN;
    if (m >= 2) {
        double ss = 0;
        for (size_t i = 0; i < n; i++)
            if (!isnan(f_gro[i]))
                ss += (f_gro[i] - out->mean) * (f_gro[i] - out->mean);
        out->se = sqrt(ss / (double)(m - 1)) / sqrt((double)m);
    }
    out->fraction = n > 0 ? (double)out->sticking / (double)n : NAN;
    out->wilson_lo = out->wilson_hi = NAN;
    if (n > 0)
        report_wilson(out->sticking, n, Z95, &out->wilson_lo, &out->wilson_hi);
}

/* ------------------------------------------------------------- labels */

static const struct {
    const char *path, *label;
} known_labels[] = {
    {"setup.aggregate.radius_over_r1", "R_agg/r1"},
    {"setup.relative_velocity", "v"},
    {"setup.impact_parameter", "b"},
    {"setup.aggregate.filling_factor", "phi"},
    {"setup.gap", "g"},
    {"time_step", "h"},
    {"effects.damping", "damping"},
};

const char *report_key_label(const proto_campaign_key *k, bool with_unit, char *buf, size_t cap)
{
    const char *label = NULL;
    for (size_t i = 0; i < sizeof known_labels / sizeof known_labels[0]; i++)
        if (strcmp(k->path, known_labels[i].path) == 0)
            label = known_labels[i].label;
    if (label == NULL) {
        const char *dot = strrchr(k->path, '.');
        label = dot != NULL ? dot + 1 : k->path;
    }
    const char *unit = k->info.unit != NULL ? k->info.unit : "";
    if (with_unit && unit[0] != '\0')
        snprintf(buf, cap, "%s (%s)", label, unit);
    else
        snprintf(buf, cap, "%s", label);
    return buf;
}

/* ---------------------------------------------------------------- runs */

typedef struct run_data {
    bool finished;
    int64_t n_total, n_target, n_projectile, n_largest, steps;
    double f_gro, time, wall;
    char outcome[16];
    bool watched; /* w holds the summary of its diagnostics.csv */
    report_watch_summary w;
} run_data;

static void read_watch(const report_run *in, const cJSON *doc, run_data *d);
static void watch_csv(const run_data *d, sbuf *b, bool header);
struct model;
static void md_watch_tables(const struct model *m, sbuf *b);

/* Reads the numbers of one run's result and checks that it is the result of
 * that run's scene. */
static report_status read_run(const proto_campaign_run *r, const report_run *in, run_data *d, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    d->f_gro = d->time = d->wall = NAN;
    if (in->result_json == NULL)
        return REPORT_OK;
    char perr[200];
    cJSON *doc = proto_json_parse_document(in->result_json, in->result_len, "result", perr, sizeof perr);
    if (doc == NULL)
        return report_fail(err, errlen, REPORT_EINVAL, "run %s: %s", r->id, perr);
    report_status st = REPORT_OK;
    const cJSON *oc = cJSON_GetObjectItemCaseSensitive(doc, "outcome");
    if (!report_json_int(doc, "n_total", &d->n_total) || !report_json_int(doc, "n_target", &d->n_target) ||
        !report_json_int(doc, "n_projectile", &d->n_projectile) || !report_json_int(doc, "n_largest", &d->n_largest) ||
        !report_json_int(doc, "steps", &d->steps) || !report_json_num(doc, "f_gro", &d->f_gro, true) ||
        !report_json_num(doc, "time", &d->time, false) || !report_json_num(doc, "wall_seconds", &d->wall, false) ||
        !cJSON_IsString(oc) || strlen(oc->valuestring) >= sizeof d->outcome) {
        st = report_fail(err, errlen, REPORT_EINVAL, "run %s: its result.json lacks a field of a result (n_total, n_target, "
                                              "n_projectile, n_largest, steps, f_gro, time, wall_seconds, outcome)",
                  r->id);
    } else {
        snprintf(d->outcome, sizeof d->outcome, "%s", oc->valuestring);
        /* the result's scene must be this run's, resolved */
        bool same;
        st = report_scene_is(cJSON_GetObjectItemCaseSensitive(doc, "scene"), &r->resolved, &same, err, errlen);
        if (st == REPORT_OK && !same)
            st = report_fail(err, errlen, REPORT_EINVAL,
                             "run %s: its result.json is the result of another scene than the run's (seed or point "
                             "differ); it was not written for this campaign",
                             r->id);
        d->finished = st == REPORT_OK;
        if (d->finished)
            read_watch(in, doc, d);
    }
    cJSON_Delete(doc);
    return st;
}

/* -------------------------------------------------------------- groups */

typedef struct group {
    size_t value;    /* index of the group key's value (0 without a group key) */
    size_t *points;  /* its points, in campaign order */
    size_t n_points;
    report_stats stats;
} group;

typedef struct model {
    const proto_campaign *c;
    const report_run *in;
    run_data *runs;
    group *groups;
    size_t n_groups;
    report_stats *point_stats; /* per point */
    size_t finished;
} model;

static void stats_of(const model *m, const size_t *points, size_t n_points, report_stats *out)
{
    size_t cap = n_points * m->c->runs_per_point + 1, n = 0;
    double *f = malloc(cap * sizeof *f);
    bool *s = malloc(cap * sizeof *s);
    if (f == NULL || s == NULL) {
        free(f);
        free(s);
        memset(out, 0, sizeof *out);
        out->mean = out->se = out->fraction = out->wilson_lo = out->wilson_hi = NAN;
        return;
    }
    for (size_t i = 0; i < n_points; i++)
        for (size_t k = 0; k < m->c->runs_per_point; k++) {
            const run_data *d = &m->runs[points[i] * m->c->runs_per_point + k];
            if (!d->finished)
                continue;
            f[n] = d->f_gro;
            s[n] = strcmp(d->outcome, "sticking") == 0;
            n++;
        }
    report_stats_compute(f, s, n, out);
    free(f);
    free(s);
}

static report_status build_model(model *m, char *err, size_t errlen)
{
    const proto_campaign *c = m->c;
    m->runs = calloc(c->n_runs + 1, sizeof *m->runs);
    m->point_stats = calloc(c->n_points + 1, sizeof *m->point_stats);
    size_t n_groups = c->group_key >= 0 ? c->keys[c->group_key].n_values : 1;
    m->groups = calloc(n_groups, sizeof *m->groups);
    if (m->runs == NULL || m->point_stats == NULL || m->groups == NULL)
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory");
    for (size_t i = 0; i < c->n_runs; i++) {
        report_status st = read_run(&c->runs[i], &m->in[i], &m->runs[i], err, errlen);
        if (st != REPORT_OK)
            return st;
        m->finished += m->runs[i].finished;
    }
    m->n_groups = n_groups;
    for (size_t g = 0; g < n_groups; g++) {
        m->groups[g].value = g;
        m->groups[g].points = calloc(c->n_points + 1, sizeof(size_t));
        if (m->groups[g].points == NULL)
            return report_fail(err, errlen, REPORT_ENOMEM, "out of memory");
    }
    for (size_t p = 0; p < c->n_points; p++) {
        size_t g = c->group_key >= 0 ? c->point_values[p * c->n_keys + (size_t)c->group_key] : 0;
        m->groups[g].points[m->groups[g].n_points++] = p;
        stats_of(m, &p, 1, &m->point_stats[p]);
    }
    for (size_t g = 0; g < n_groups; g++)
        stats_of(m, m->groups[g].points, m->groups[g].n_points, &m->groups[g].stats);
    return REPORT_OK;
}

static void free_model(model *m)
{
    for (size_t g = 0; m->groups != NULL && g < m->n_groups; g++)
        free(m->groups[g].points);
    free(m->groups);
    free(m->runs);
    free(m->point_stats);
}

/* "R_agg/r1 = 30" (or "all runs" without a group key). */
static const char *group_title(const model *m, const group *g, char *buf, size_t cap)
{
    const proto_campaign *c = m->c;
    if (c->group_key < 0 || g->n_points == 0) {
        snprintf(buf, cap, "all runs");
        return buf;
    }
    char label[80], val[64];
    report_key_label(&c->keys[c->group_key], false, label, sizeof label);
    snprintf(buf, cap, "%s = %s", label, report_value_text(c, g->points[0], (size_t)c->group_key, val, sizeof val));
    return buf;
}

/* ---------------------------------------------------------------- csv */

static void write_runs_csv(const model *m, sbuf *b)
{
    const proto_campaign *c = m->c;
    char t[128];
    report_sb_printf(b, "job,point,");
    for (size_t k = 0; k < c->n_keys; k++)
        report_csv_field(b, c->keys[k].path, false);
    report_sb_printf(b, "run,seed,state,n_total,n_target,n_largest,f_gro,outcome,steps,time,wall_seconds");
    watch_csv(NULL, b, true);
    for (size_t i = 0; i < c->n_runs; i++) {
        const proto_campaign_run *r = &c->runs[i];
        const run_data *d = &m->runs[i];
        report_sb_printf(b, "%s,%zu,", r->id, r->point);
        for (size_t k = 0; k < c->n_keys; k++)
            report_csv_field(b, report_value_text(c, r->point, k, t, sizeof t), false);
        report_sb_printf(b, "%u,%" PRIu64 ",", r->run, r->seed);
        report_csv_field(b, m->in[i].state != NULL ? m->in[i].state : "", false);
        if (d->finished) {
            char a1[40], a2[40], a3[40];
            report_sb_printf(b, "%" PRId64 ",%" PRId64 ",%" PRId64 ",%s,%s,%" PRId64 ",%s,%s", d->n_total, d->n_target,
                      d->n_largest, report_num(a1, sizeof a1, d->f_gro), d->outcome, d->steps, report_num(a2, sizeof a2, d->time),
                      report_num(a3, sizeof a3, d->wall));
        } else {
            report_sb_printf(b, ",,,,,,,");
        }
        watch_csv(d, b, false);
    }
}

static void stats_csv(sbuf *b, const report_stats *s)
{
    char a[40], e[40], f[40], lo[40], hi[40];
    report_sb_printf(b, "%s,%s,%zu,%s,%s,%s\n", report_num(a, sizeof a, s->mean), report_num(e, sizeof e, s->se), s->sticking,
              report_num(f, sizeof f, s->fraction), report_num(lo, sizeof lo, s->wilson_lo), report_num(hi, sizeof hi, s->wilson_hi));
}

static void write_summary_csv(const model *m, sbuf *b)
{
    const proto_campaign *c = m->c;
    char t[128];
    report_sb_printf(b, "level,");
    for (size_t k = 0; k < c->n_keys; k++)
        report_csv_field(b, c->keys[k].path, false);
    report_sb_printf(b, "n_runs,n_finished,");
    for (size_t k = 1; k <= c->runs_per_point; k++)
        report_sb_printf(b, "n_largest_run%zu,", k);
    report_sb_printf(b, "f_gro_mean,f_gro_se,sticking,sticking_fraction,wilson_low,wilson_high\n");
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        for (size_t i = 0; i < gr->n_points; i++) {
            size_t p = gr->points[i];
            report_sb_printf(b, "point,");
            for (size_t k = 0; k < c->n_keys; k++)
                report_csv_field(b, report_value_text(c, p, k, t, sizeof t), false);
            report_sb_printf(b, "%zu,%zu,", c->runs_per_point, m->point_stats[p].n);
            for (size_t k = 0; k < c->runs_per_point; k++) {
                const run_data *d = &m->runs[p * c->runs_per_point + k];
                if (d->finished)
                    report_sb_printf(b, "%" PRId64 ",", d->n_largest);
                else
                    report_sb_printf(b, ",");
            }
            stats_csv(b, &m->point_stats[p]);
        }
        report_sb_printf(b, "%s,", c->group_key >= 0 ? "group" : "all");
        for (size_t k = 0; k < c->n_keys; k++)
            report_csv_field(b, (int)k == c->group_key && gr->n_points > 0 ? report_value_text(c, gr->points[0], k, t, sizeof t) : "",
                      false);
        report_sb_printf(b, "%zu,%zu,", gr->n_points * c->runs_per_point, gr->stats.n);
        for (size_t k = 0; k < c->runs_per_point; k++)
            report_sb_printf(b, ",");
        stats_csv(b, &gr->stats);
    }
}

/* ------------------------------------------------------------- figures */

/* Whether the x key is numeric everywhere, and positive over a factor >= 3. */
static void x_axis(const model *m, bool *numeric, bool *logx)
{
    const proto_campaign *c = m->c;
    *numeric = c->x_key >= 0;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t p = 0; *numeric && p < c->n_points; p++) {
        double x = proto_campaign_number(c, p, (size_t)c->x_key);
        if (isnan(x))
            *numeric = false;
        lo = x < lo ? x : lo;
        hi = x > hi ? x : hi;
    }
    *logx = *numeric && lo > 0 && hi >= 3 * lo;
}

/* The output file, title and axis labels of one figure. */
static void gp_figure(sbuf *b, const char *png, const char *title, const char *xlabel, const char *ylabel)
{
    const char *keys[4] = {"set output ", "\nset title ", "\nset xlabel ", "\nset ylabel "};
    const char *vals[4] = {png, title, xlabel, ylabel};
    for (int i = 0; i < 4; i++) {
        report_sb_printf(b, "%s", keys[i]);
        report_gp_quote(b, vals[i]);
    }
    report_sb_printf(b, "\n");
}

static void write_figure_data(const model *m, sbuf *v, sbuf *r)
{
    const proto_campaign *c = m->c;
    bool numeric, logx;
    x_axis(m, &numeric, &logx);
    char a[40], t[128];
    /* f_gro_vs_v.dat: one block per group (gnuplot `index g`): x, mean, each run, label */
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        report_sb_printf(v, "# %s\n", group_title(m, gr, t, sizeof t));
        for (size_t i = 0; i < gr->n_points; i++) {
            size_t p = gr->points[i];
            if (numeric)
                report_sb_printf(v, "%s", report_num(a, sizeof a, proto_campaign_number(c, p, (size_t)c->x_key)));
            else
                report_sb_printf(v, "%zu", i);
            report_sb_printf(v, " %s", isnan(m->point_stats[p].mean) ? "NaN" : report_num(a, sizeof a, m->point_stats[p].mean));
            for (size_t k = 0; k < c->runs_per_point; k++) {
                const run_data *d = &m->runs[p * c->runs_per_point + k];
                report_sb_printf(v, " %s", d->finished && !isnan(d->f_gro) ? report_num(a, sizeof a, d->f_gro) : "NaN");
            }
            report_sb_printf(v, "\n");
        }
        report_sb_printf(v, "\n\n");
    }
    /* f_gro_mean_vs_R.dat: x, mean, se, fraction, wilson lo, hi */
    bool gnum = c->group_key >= 0;
    for (size_t g = 0; gnum && g < m->n_groups; g++)
        gnum = m->groups[g].n_points > 0 && !isnan(proto_campaign_number(c, m->groups[g].points[0], (size_t)c->group_key));
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        const report_stats *s = &gr->stats;
        if (gnum)
            report_sb_printf(r, "%s", report_num(a, sizeof a, proto_campaign_number(c, gr->points[0], (size_t)c->group_key)));
        else
            report_sb_printf(r, "%zu", g);
        char e[40], f[40], lo[40], hi[40];
        report_sb_printf(r, " %s %s %s %s %s\n", isnan(s->mean) ? "NaN" : report_num(a, sizeof a, s->mean),
                  isnan(s->se) ? "0" : report_num(e, sizeof e, s->se), isnan(s->fraction) ? "NaN" : report_num(f, sizeof f, s->fraction),
                  isnan(s->wilson_lo) ? "NaN" : report_num(lo, sizeof lo, s->wilson_lo),
                  isnan(s->wilson_hi) ? "NaN" : report_num(hi, sizeof hi, s->wilson_hi));
    }
}

/* figures.gp: file names relative to the report folder, where gnuplot runs. */
static void write_figure_script(const model *m, sbuf *b)
{
    const proto_campaign *c = m->c;
    bool numeric, logx;
    x_axis(m, &numeric, &logx);
    char xl[96] = "point", gl[96] = "group", path[PATH_MAX + 64], t[256], a[40];
    if (c->x_key >= 0)
        report_key_label(&c->keys[c->x_key], true, xl, sizeof xl);
    if (c->group_key >= 0)
        report_key_label(&c->keys[c->group_key], true, gl, sizeof gl);
    if (c->group_key >= 0 && c->keys[c->group_key].info.unit[0] == '\0' &&
        strcmp(c->keys[c->group_key].path, "setup.aggregate.radius_over_r1") == 0)
        snprintf(gl, sizeof gl, "R_agg/r1 (aggregate radius in monomer radii)");
    report_sb_printf(b, "# figures of campaign %s (written by libdustreport; run: gnuplot figures.gp)\n", c->name);
    report_sb_printf(b, "set terminal pngcairo size 1100,720 noenhanced font 'sans,11'\n");
    report_sb_printf(b, "set datafile missing 'NaN'\nset grid\nset key outside right top\n");
    report_sb_printf(b, "set yrange [-1.05:1.05]\nset offsets graph 0.04, graph 0.04, 0, 0\n");

    /* 1: f_gro against x */
    snprintf(t, sizeof t, "Campaign %s: growth efficiency against %s", c->name, xl);
    gp_figure(b, "f_gro_vs_v.png", t, xl, "f_gro = (N_lar - N_tar) / N_pro");
    report_sb_printf(b, logx ? "set logscale x\nset autoscale xfix\n" : "unset logscale x\n");
    if (logx && c->keys[c->x_key].n_values <= 15) {
        /* a log axis over less than a few decades has too few tics of its own: one per value */
        const proto_campaign_key *xk = &c->keys[c->x_key];
        report_sb_printf(b, "set xtics (");
        for (size_t i = 0; i < xk->n_values; i++)
            report_sb_printf(b, "%s'%.3g' %s", i ? ", " : "", xk->numbers[i], report_num(a, sizeof a, xk->numbers[i]));
        report_sb_printf(b, ")\n");
    }
    snprintf(path, sizeof path, "f_gro_vs_v.dat");
    report_sb_printf(b, "plot ");
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        int lc = (int)g + 1;
        if (g > 0)
            report_sb_printf(b, ", \\\n     ");
        report_gp_quote(b, path);
        report_sb_printf(b, " index %zu using 1:2 with linespoints lw 2 pt 7 ps 1.2 lc %d title ", g, lc);
        report_gp_quote(b, group_title(m, gr, t, sizeof t));
        for (size_t k = 0; k < c->runs_per_point; k++) {
            report_sb_printf(b, ", \\\n     ");
            report_gp_quote(b, path);
            report_sb_printf(b, " index %zu using 1:%zu with points pt 2 ps 0.9 lc %d %s", g, k + 3, lc,
                      g == 0 && k == 0 ? "title 'single runs'" : "notitle");
        }
        if (!isnan(gr->stats.mean)) {
            snprintf(t, sizeof t, "f_gro,mean = %.3f", gr->stats.mean);
            report_sb_printf(b, ", \\\n     %s with lines dt 2 lw 1.5 lc %d title ", report_num(a, sizeof a, gr->stats.mean), lc);
            report_gp_quote(b, t);
        }
    }
    report_sb_printf(b, "\n");

    /* 2: f_gro,mean against the group key */
    report_sb_printf(b, "unset logscale x\nset autoscale x\nset xtics autofreq\nset offsets 0, 0, 0, 0\n"
                 "set key inside left bottom box opaque\n");
    snprintf(t, sizeof t, "Campaign %s: sticking probability against %s", c->name, gl);
    gp_figure(b, "f_gro_mean_vs_R.png", t, gl, "f_gro,mean +- SE; sticking fraction (95 % Wilson)");
    bool gnum = c->group_key >= 0;
    for (size_t g = 0; gnum && g < m->n_groups; g++)
        gnum = m->groups[g].n_points > 0 && !isnan(proto_campaign_number(c, m->groups[g].points[0], (size_t)c->group_key));
    double lo = INFINITY, hi = -INFINITY;
    for (size_t g = 0; g < m->n_groups; g++) {
        double x = gnum ? proto_campaign_number(c, m->groups[g].points[0], (size_t)c->group_key) : (double)g;
        lo = x < lo ? x : lo;
        hi = x > hi ? x : hi;
    }
    double pad = hi > lo ? 0.08 * (hi - lo) : 1.0, dx = hi > lo ? 0.01 * (hi - lo) : 0.05;
    char l1[40], l2[40], d1[40];
    report_sb_printf(b, "set xrange [%s:%s]\n", report_num(l1, sizeof l1, lo - pad), report_num(l2, sizeof l2, hi + pad));
    if (!gnum) {
        report_sb_printf(b, "set xtics (");
        for (size_t g = 0; g < m->n_groups; g++) {
            if (g > 0)
                report_sb_printf(b, ", ");
            report_gp_quote(b, group_title(m, &m->groups[g], t, sizeof t));
            report_sb_printf(b, " %zu", g);
        }
        report_sb_printf(b, ")\n");
    }
    snprintf(path, sizeof path, "f_gro_mean_vs_R.dat");
    report_sb_printf(b, "plot ");
    report_gp_quote(b, path);
    report_sb_printf(b, " using 1:2:3 with yerrorlines lw 2 pt 7 ps 1.4 lc 1 title 'f_gro,mean +- SE', \\\n     ");
    report_gp_quote(b, path);
    report_sb_printf(b, " using ($1+%s):4:5:6 with yerrorbars pt 6 ps 1.2 lc 2 title 'sticking fraction, 95 %% Wilson interval'\n",
              report_num(d1, sizeof d1, dx));
}

/* ------------------------------------------------------------ report.md */

static void md_stats_row(sbuf *b, const char *title, const report_stats *s, size_t n_runs)
{
    char lo[40], hi[40];
    report_sb_printf(b, "| %s | %zu of %zu | ", title, s->n, n_runs);
    if (isnan(s->mean))
        report_sb_printf(b, "— | ");
    else if (isnan(s->se))
        report_sb_printf(b, "%.3f (SE needs 2 runs) | ", s->mean);
    else
        report_sb_printf(b, "%.3f ± %.3f | ", s->mean, s->se);
    if (s->n == 0)
        report_sb_printf(b, "— | — |\n");
    else
        report_sb_printf(b, "%zu/%zu = %.3f | %s – %s |\n", s->sticking, s->n, s->fraction,
                  (snprintf(lo, sizeof lo, "%.3f", s->wilson_lo), lo), (snprintf(hi, sizeof hi, "%.3f", s->wilson_hi), hi));
}

static void write_report_md(const model *m, sbuf *b, const char *figures_note)
{
    const proto_campaign *c = m->c;
    char t[200], t2[200];
    report_sb_printf(b, "# Campaign %s\n\n", c->name);
    if (c->description[0])
        report_sb_printf(b, "%s\n\n", c->description);
    report_sb_printf(b, "%zu runs: %zu point%s", c->n_runs, c->n_points, c->n_points == 1 ? "" : "s");
    if (c->n_keys > 0) {
        report_sb_printf(b, " (");
        for (size_t k = 0; k < c->n_keys; k++)
            report_sb_printf(b, "%s%s: %zu value%s", k ? " × " : "", report_key_label(&c->keys[k], false, t, sizeof t),
                      c->keys[k].n_values, c->keys[k].n_values == 1 ? "" : "s");
        report_sb_printf(b, ")");
    }
    report_sb_printf(b, " × %zu run%s with their own aggregates. ", c->runs_per_point, c->runs_per_point == 1 ? "" : "s");
    size_t unfinished = c->n_runs - m->finished;
    report_sb_printf(b, "%zu finished", m->finished);
    if (unfinished > 0) {
        /* counts by state, in the order they first appear */
        report_sb_printf(b, "; %zu not finished and left out of the statistics (", unfinished);
        bool first = true;
        for (size_t i = 0; i < c->n_runs; i++) {
            if (m->runs[i].finished)
                continue;
            const char *s = m->in[i].state != NULL ? m->in[i].state : "unknown";
            bool seen = false;
            for (size_t j = 0; j < i && !seen; j++)
                seen = !m->runs[j].finished && strcmp(m->in[j].state != NULL ? m->in[j].state : "unknown", s) == 0;
            if (seen)
                continue;
            size_t n = 0;
            for (size_t j = i; j < c->n_runs; j++)
                n += !m->runs[j].finished && strcmp(m->in[j].state != NULL ? m->in[j].state : "unknown", s) == 0;
            report_sb_printf(b, "%s%zu %s", first ? "" : ", ", n, s);
            first = false;
        }
        report_sb_printf(b, ")");
    }
    report_sb_printf(b, ".\n\n");
    report_sb_printf(b, "Each run's growth efficiency is f_gro = (N_lar − N_tar)/N_pro, with N_lar the particles in the "
                 "largest remnant. f_gro,mean is the mean over the finished runs of a group, ± its standard error "
                 "s/√n (s the sample standard deviation). A run sticks when its outcome is `sticking` "
                 "(f_gro > 0.5); the sticking fraction has a 95 %% Wilson score interval.\n\n");

    /* statistics per group */
    char ghb[96];
    const char *gh = c->group_key >= 0 ? report_key_label(&c->keys[c->group_key], false, ghb, sizeof ghb) : "runs";
    report_sb_printf(b, "## f_gro,mean per %s\n\n| %s | finished | f_gro,mean ± SE | sticking | 95 %% Wilson interval |\n"
                 "|---|---:|---:|---:|---:|\n",
              gh, gh);
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        char v[64] = "all";
        if (c->group_key >= 0 && gr->n_points > 0)
            report_value_text(c, gr->points[0], (size_t)c->group_key, v, sizeof v);
        md_stats_row(b, v, &gr->stats, gr->n_points * c->runs_per_point);
    }
    report_sb_printf(b, "\n");

    /* the appendix tables */
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        report_sb_printf(b, "## %s\n\n", group_title(m, gr, t, sizeof t));
        /* N_tar and N_pro, when one value holds for the group */
        int64_t ntar = -1, npro = -1;
        bool one = true;
        for (size_t i = 0; i < gr->n_points; i++)
            for (size_t k = 0; k < c->runs_per_point; k++) {
                const run_data *d = &m->runs[gr->points[i] * c->runs_per_point + k];
                if (!d->finished)
                    continue;
                if (ntar < 0) {
                    ntar = d->n_target;
                    npro = d->n_projectile;
                } else if (d->n_target != ntar || d->n_projectile != npro) {
                    one = false;
                }
            }
        if (ntar >= 0 && one)
            report_sb_printf(b, "N_tar = %" PRId64 ", N_pro = %" PRId64 "; sticking collisions have N_lar = %" PRId64
                         ".\n\n",
                      ntar, npro, ntar + npro);
        /* row labels: the keys other than the group key */
        report_sb_printf(b, "|");
        size_t cols = 0;
        for (size_t k = 0; k < c->n_keys; k++)
            if ((int)k != c->group_key) {
                report_sb_printf(b, " %s |", report_key_label(&c->keys[k], true, t2, sizeof t2));
                cols++;
            }
        if (cols == 0) {
            report_sb_printf(b, " point |");
            cols = 1;
        }
        for (size_t k = 1; k <= c->runs_per_point; k++)
            report_sb_printf(b, " N_lar run %zu |", k);
        report_sb_printf(b, " mean f_gro |\n|");
        for (size_t k = 0; k < cols + c->runs_per_point + 1; k++)
            report_sb_printf(b, "---:|");
        report_sb_printf(b, "\n");
        for (size_t i = 0; i < gr->n_points; i++) {
            size_t p = gr->points[i];
            report_sb_printf(b, "|");
            bool any = false;
            for (size_t k = 0; k < c->n_keys; k++)
                if ((int)k != c->group_key) {
                    char v[64];
                    double d = proto_campaign_number(c, p, k);
                    if (!isnan(d))
                        snprintf(v, sizeof v, "%.4g", d);
                    else
                        report_value_text(c, p, k, v, sizeof v);
                    report_sb_printf(b, " %s |", v);
                    any = true;
                }
            if (!any)
                report_sb_printf(b, " %zu |", p);
            for (size_t k = 0; k < c->runs_per_point; k++) {
                size_t ri = p * c->runs_per_point + k;
                const run_data *d = &m->runs[ri];
                if (d->finished)
                    report_sb_printf(b, " %" PRId64 " |", d->n_largest);
                else
                    report_sb_printf(b, " (%s) |", m->in[ri].state != NULL ? m->in[ri].state : "unknown");
            }
            const report_stats *s = &m->point_stats[p];
            if (isnan(s->mean))
                report_sb_printf(b, " — |\n");
            else if (s->n < c->runs_per_point)
                report_sb_printf(b, " %.3f (%zu of %zu) |\n", s->mean, s->n, c->runs_per_point);
            else
                report_sb_printf(b, " %.3f |\n", s->mean);
        }
        report_sb_printf(b, "\n");
    }

    md_watch_tables(m, b);

    /* figures */
    report_sb_printf(b, "## Figures\n\n");
    if (figures_note != NULL) {
        report_sb_printf(b, "Not drawn: %s\n", figures_note);
    } else {
        report_sb_printf(b, "![f_gro against %s](f_gro_vs_v.png)\n\n",
                  c->x_key >= 0 ? report_key_label(&c->keys[c->x_key], false, t, sizeof t) : "the point");
        report_sb_printf(b, "![f_gro,mean against %s](f_gro_mean_vs_R.png)\n", gh);
    }
    double wall = 0;
    for (size_t i = 0; i < c->n_runs; i++)
        wall += m->runs[i].finished ? m->runs[i].wall : 0.0;
    char w[32];
    report_sb_printf(b, "\nWall time of the finished runs, summed: %s. Every run's numbers are in runs.csv, these tables "
                 "in summary.csv.\n",
              proto_format_duration(w, sizeof w, wall));
}

/* ------------------------------------------- compression and energies */

/* The summary of the run's diagnostics.csv at its decision (result.json's
 * decision.step; never decided: the last row).  A missing or unreadable
 * file leaves the columns empty; it never fails the report. */
static void read_watch(const report_run *in, const cJSON *doc, run_data *d)
{
    d->watched = false;
    if (in->diagnostics_csv == NULL)
        return;
    int64_t step = -1;
    const cJSON *dec = cJSON_GetObjectItemCaseSensitive(doc, "decision");
    if (cJSON_IsObject(dec) && !report_json_int(dec, "step", &step))
        return;
    report_diag dg;
    char e[200];
    if (report_diag_parse(in->diagnostics_csv, in->diagnostics_len, &dg, e, sizeof e) != REPORT_OK)
        return;
    d->watched = report_watch_summarize(&dg, step, &d->w, e, sizeof e) == REPORT_OK;
    report_diag_free(&dg);
}

/* The diagnostics columns of runs.csv (header, or the fields of d), with the line's end. */
static void watch_csv(const run_data *d, sbuf *b, bool header)
{
    if (header) {
        report_sb_printf(b, ",max_compression_length,partition_step,kin_share,normal_share,sliding_share,rolling_share,"
                     "twisting_share,damping_share\n");
        return;
    }
    if (!d->finished || !d->watched) {
        report_sb_printf(b, ",,,,,,,,\n");
        return;
    }
    const double v[7] = {d->w.kin, d->w.normal, d->w.sliding, d->w.rolling, d->w.twisting, d->w.damping,
                         d->w.max_compression};
    char a[40];
    report_sb_printf(b, ",%s,%" PRId64, report_num(a, sizeof a, v[6]), d->w.step);
    for (int i = 0; i < 6; i++)
        report_sb_printf(b, ",%s", report_num(a, sizeof a, v[i]));
    report_sb_printf(b, "\n");
}

/* Per group: each finished run with a diagnostics.csv, its maximum
 * compression length and where the impact energy is at the decision. */
static void md_watch_tables(const model *m, sbuf *b)
{
    const proto_campaign *c = m->c;
    char t[200], t2[120];
    for (size_t g = 0; g < m->n_groups; g++) {
        const group *gr = &m->groups[g];
        size_t n = 0;
        for (size_t i = 0; i < gr->n_points; i++)
            for (size_t k = 0; k < c->runs_per_point; k++)
                n += m->runs[gr->points[i] * c->runs_per_point + k].watched;
        if (n == 0)
            continue;
        report_sb_printf(b, "## Compression and energy partition: %s\n\n", group_title(m, gr, t, sizeof t));
        report_sb_printf(b, "Maximum compression length over the run (docs/diagnostics.md); energies at the decision "
                     "(the last diagnostics row at or before it; the run's end when never decided) as shares of "
                     "the initial kinetic energy.\n\n|");
        size_t cols = 0;
        for (size_t k = 0; k < c->n_keys; k++)
            if ((int)k != c->group_key) {
                report_sb_printf(b, " %s |", report_key_label(&c->keys[k], true, t2, sizeof t2));
                cols++;
            }
        report_sb_printf(b, " run | outcome | max compression (µm) | kinetic | normal | sliding | rolling | twisting | "
                     "damping |\n|");
        for (size_t k = 0; k < cols + 9; k++)
            report_sb_printf(b, "---:|");
        report_sb_printf(b, "\n");
        for (size_t i = 0; i < gr->n_points; i++)
            for (size_t k = 0; k < c->runs_per_point; k++) {
                size_t p = gr->points[i];
                const run_data *d = &m->runs[p * c->runs_per_point + k];
                if (!d->watched)
                    continue;
                report_sb_printf(b, "|");
                for (size_t q = 0; q < c->n_keys; q++)
                    if ((int)q != c->group_key) {
                        char v[64];
                        double x = proto_campaign_number(c, p, q);
                        if (!isnan(x))
                            snprintf(v, sizeof v, "%.4g", x);
                        else
                            report_value_text(c, p, q, v, sizeof v);
                        report_sb_printf(b, " %s |", v);
                    }
                report_sb_printf(b, " %zu | %s | %.4g | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n", k + 1, d->outcome,
                          d->w.max_compression * 1e6, d->w.kin, d->w.normal, d->w.sliding, d->w.rolling, d->w.twisting,
                          d->w.damping);
            }
        report_sb_printf(b, "\n");
    }
}

/* ---------------------------------------------------------------- main */

report_status report_write(const proto_campaign *c, const report_run *runs, const char *out_dir,
                           const report_options *o, char *err, size_t errlen)
{
    if (c->search.on) /* a threshold search: report_search.c */
        return report_search_write(c, runs, out_dir, o, err, errlen);
    report_options def = report_options_default();
    if (o == NULL)
        o = &def;
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    model m;
    memset(&m, 0, sizeof m);
    m.c = c;
    m.in = runs;
    report_status st = build_model(&m, err, errlen);
    if (st != REPORT_OK) {
        free_model(&m);
        return st;
    }
    if (report_mkdir_p(out_dir) != 0) {
        free_model(&m);
        return report_fail(err, errlen, REPORT_EIO, "cannot create %s: %s", out_dir, strerror(errno));
    }
    char absdir[PATH_MAX];
    static const char *const figure_pngs[2] = {"f_gro_vs_v.png", "f_gro_mean_vs_R.png"};
    if (realpath(out_dir, absdir) == NULL) {
        free_model(&m);
        return report_fail(err, errlen, REPORT_EIO, "cannot resolve %s: %s", out_dir, strerror(errno));
    }
    sbuf runs_csv = {0}, summary = {0}, vdat = {0}, rdat = {0}, gp = {0}, md = {0};
    write_runs_csv(&m, &runs_csv);
    write_summary_csv(&m, &summary);
    write_figure_data(&m, &vdat, &rdat);
    write_figure_script(&m, &gp);
    if ((st = report_write_file(absdir, "runs.csv", &runs_csv, err, errlen)) == REPORT_OK &&
        (st = report_write_file(absdir, "summary.csv", &summary, err, errlen)) == REPORT_OK &&
        (st = report_write_file(absdir, "f_gro_vs_v.dat", &vdat, err, errlen)) == REPORT_OK &&
        (st = report_write_file(absdir, "f_gro_mean_vs_R.dat", &rdat, err, errlen)) == REPORT_OK &&
        (st = report_write_file(absdir, "figures.gp", &gp, err, errlen)) == REPORT_OK) {
        report_status fig = REPORT_OK;
        char note[600] = "";
        bool drawn = false;
        if (!o->figures)
            snprintf(note, sizeof note, "figures were not asked for.");
        else if (m.finished == 0)
            snprintf(note, sizeof note, "no run has finished yet.");
        else if ((fig = report_gnuplot_run(o->gnuplot != NULL ? o->gnuplot : "gnuplot", absdir, "figures.gp",
                                           figure_pngs, 2, note, sizeof note)) == REPORT_OK)
            drawn = true;
        write_report_md(&m, &md, drawn ? NULL : note);
        st = report_write_file(absdir, "report.md", &md, err, errlen);
        if (st == REPORT_OK && fig != REPORT_OK)
            st = report_fail(err, errlen, fig, "%s", note);
    }
    free(runs_csv.s);
    free(summary.s);
    free(vdat.s);
    free(rdat.s);
    free(gp.s);
    free(md.s);
    free_model(&m);
    return st;
}
