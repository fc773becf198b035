/*
 * stats.c -- bench_accuracy's statistics: the figures of each (scheme, h)
 * against the reference, the default-step rule, the regime rows, the
 * sensitivity copies and Fisher's exact test.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "accuracy.h"

static void thr_stats(const cell *c, int d, double *worst, double *mean, double *mabs)
{
    double w = 0.0, s = 0.0, a = 0.0;
    int nu = 0, bad = c->n_thr[d] == 0;
    for (int i = 0; i < c->n_thr[d]; i++) {
        double e = c->thr_err[d][i], p = c->thr_phase[d][i];
        if (!isfinite(e))
            bad = 1;
        if (fabs(e) > fabs(w))
            w = e;
        if (p > 0.002 && p < 0.998) { /* the uniform phases */
            s += e;
            a += fabs(e);
            nu++;
        }
    }
    *worst = bad ? NAN : 100.0 * w;
    *mean = (bad || !nu) ? NAN : 100.0 * s / nu;
    *mabs = (bad || !nu) ? NAN : 100.0 * a / nu;
}

int outcome_same(const agg_rec *a, const agg_rec *b)
{
    return strcmp(a->outcome, b->outcome) == 0;
}

row row_make(int si, int k)
{
    row r;
    memset(&r, 0, sizeof r);
    const cell *c = &cells[si][k], *ref = &cells[si][0];
    for (int d = 0; d < 2; d++)
        thr_stats(c, d, &r.thr_worst[d], &r.thr_mean[d], &r.thr_mabs[d]);
    for (int i = 0; i < N_REST; i++) {
        double w = c->n_rest[i] ? 0.0 : NAN;
        for (int p = 0; p < c->n_rest[i]; p++)
            w = isfinite(c->rest_err[i][p]) ? fmax(w, fabs(c->rest_err[i][p])) : NAN;
        r.rest_worst[i] = w;
    }
    for (int e = 0; e < 2; e++) {
        r.clus[e] = c->clus[e];
        r.clus_events[e] = c->clus_events[e];
    }
    double cpu = 0.0, sim = 0.0, dn = 0.0, df = 0.0, ed = 0.0;
    for (int i = 0; i < c->n_agg; i++) {
        const agg_rec *a = &c->agg[i], *b = agg_find(ref, a->radius, a->v, a->seed);
        cpu += a->cpu;
        sim += a->time;
        ed += fabs(a->edrift);
        r.n_decided += strcmp(a->stopped, "decided") == 0;
        if (!b)
            continue;
        r.agg_n++;
        dn += fabs((double)a->n_largest - (double)b->n_largest) / (double)a->n_total;
        df += fabs(a->f_gro - b->f_gro);
        r.dfgro_max = fmax(r.dfgro_max, fabs(a->f_gro - b->f_gro));
        r.agg_changed += !outcome_same(a, b);
    }
    r.dnlar = r.agg_n ? dn / r.agg_n : NAN;
    r.dfgro_mean = r.agg_n ? df / r.agg_n : NAN;
    if (!r.agg_n)
        r.dfgro_max = NAN;
    r.agree = r.agg_n ? 100.0 * (r.agg_n - r.agg_changed) / r.agg_n : NAN;
    r.edrift = c->n_agg ? ed / c->n_agg : NAN;
    r.cpu_per_us = sim > 0.0 ? cpu / (sim * 1e6) : NAN;
    r.cost_rel = NAN;
    r.complete = c->n_thr[0] && c->n_thr[1] && c->n_rest[0] && isfinite(c->clus[0]) && isfinite(c->clus[1]) &&
                 c->n_agg > 0;
    return r;
}

/* The rule of the default step for one scheme: index of the largest h that
 * passes together with every smaller h, or -1. */
int rule_pick(const row *rows, int *first_fail, char *why, size_t cap)
{
    int pick = -1;
    *first_fail = -1;
    why[0] = '\0';
    for (int k = 0; k < N_H; k++) {
        const row *r = &rows[k];
        int thr_ok = fabs(r->thr_worst[0]) < 1.0 && fabs(r->thr_worst[1]) < 1.0;
        int cls_ok = r->agg_n > 0 && r->agree >= 95.0;
        if (thr_ok && cls_ok) {
            pick = k;
            continue;
        }
        *first_fail = k;
        size_t n = 0;
        if (!thr_ok)
            n += (size_t)snprintf(why + n, cap - n, "worst-phase threshold error %+.2f %% (undamped), %+.2f %% "
                                                    "(damped)",
                                  r->thr_worst[0], r->thr_worst[1]);
        if (!cls_ok && n < cap)
            snprintf(why + n, cap - n, "%soutcome classes agree in %.0f %% of the runs (%d of %d changed)",
                     n ? "; " : "", r->agree, r->agg_changed, r->agg_n);
        break;
    }
    return pick;
}

/* -------------------------------------------------- regime and drift */

/* The run of a case at (scheme, step): copy kp (0: the regime run), or NULL. */
static const reg_rec *reg_find_copy(int si, int k, double radius, double phi, double v, unsigned seed, int kp)
{
    for (int i = 0; i < n_regs; i++) {
        const reg_rec *g = &regs[i];
        if (g->si == si && g->k == k && g->radius == radius && g->phi == phi && g->v == v && g->seed == seed &&
            g->kp == kp)
            return g;
    }
    return NULL;
}

const reg_rec *reg_find(int si, int k, double radius, double phi, double v, unsigned seed)
{
    return reg_find_copy(si, k, radius, phi, v, seed, 0);
}

/* Per-(scheme, step) figures of the regime runs against the reference
 * (substep at the smallest step); bed = cases below R_agg/r1 = 30. */

reg_row reg_row_make(const plan *pl, int si, int k)
{
    reg_row r;
    memset(&r, 0, sizeof r);
    double df = 0.0;
    for (int c = 0; c < pl->n_reg; c++) {
        const regime_case *rc = &pl->reg[c];
        const reg_rec *g = reg_find(si, k, rc->radius, rc->phi, rc->v, rc->seed);
        const int kref = regime_ref_k(rc->radius);
        const reg_rec *ref = reg_find(1, kref, rc->radius, rc->phi, rc->v, rc->seed);
        if (!g)
            continue;
        r.n++;
        r.decided += strcmp(g->stopped, "decided") == 0;
        if (rc->radius >= 30) {
            r.big_cpu += g->cpu;
            r.big_sim += g->time;
        } else {
            r.bed_cpu += g->cpu;
            r.bed_sim += g->time;
        }
        if (!ref || (si == 1 && k == kref))
            continue;
        r.compared++;
        r.agree += strcmp(g->outcome, ref->outcome) == 0;
        double d = fabs(g->f_gro - ref->f_gro);
        df += d;
        r.dfgro_max = fmax(r.dfgro_max, d);
    }
    r.dfgro_mean = r.compared ? df / r.compared : NAN;
    if (!r.compared)
        r.dfgro_max = NAN;
    return r;
}

const char *outcome_short(const char *o)
{
    return !strcmp(o, "sticking") ? "S" : !strcmp(o, "bouncing") ? "B" : !strcmp(o, "fragmentation") ? "F" : "?";
}

/* The runs (K = 0 and the sensitivity copies) of a case at (scheme, h):
 * how many, how many stick, their mean f_gro, and their classes in K
 * order as letters. */

sens_row sens_row_make(int si, int k, const regime_case *rc, int n_copies)
{
    sens_row r;
    memset(&r, 0, sizeof r);
    size_t at = 0;
    for (int kp = 0; kp <= n_copies; kp++) {
        const reg_rec *g = reg_find_copy(si, k, rc->radius, rc->phi, rc->v, rc->seed, kp);
        if (!g)
            continue;
        r.n++;
        r.stick += strcmp(g->outcome, "sticking") == 0;
        r.fgro_mean += g->f_gro;
        if (at + 1 < sizeof r.classes)
            r.classes[at++] = outcome_short(g->outcome)[0];
    }
    r.classes[at] = '\0';
    r.fgro_mean = r.n ? r.fgro_mean / r.n : NAN;
    return r;
}

/* The sensitivity case of this regime case, or NULL. */
const sens_case *sens_of(const regime_case *rc)
{
    for (size_t c = 0; c < sizeof sens_full / sizeof sens_full[0]; c++)
        if (sens_full[c].c.radius == rc->radius && sens_full[c].c.phi == rc->phi && sens_full[c].c.v == rc->v &&
            sens_full[c].c.seed == rc->seed)
            return &sens_full[c];
    return NULL;
}

/* Whether the `substep` runs of a case (run and copies) at the steps finer
 * than the default, the reference included, give both classes (sticking
 * and not): the case sits on the boundary within those steps' own
 * differences; -1 when it has no copies. */
int sens_finer_both(const regime_case *rc, int def_k)
{
    const sens_case *sc = sens_of(rc);
    if (!sc)
        return -1;
    int n = 0, stick = 0;
    for (int k = regime_ref_k(rc->radius); k < def_k; k++) {
        sens_row r = sens_row_make(1, k, rc, sc->n);
        n += r.n;
        stick += r.stick;
    }
    if (n < 2)
        return -1;
    return stick > 0 && stick < n;
}

/* Two-sided Fisher exact test of the 2x2 table (a of m; c of n): the
 * probability, for equal proportions and these margins, of a table no more
 * likely than this one. */
double fisher_p(int a, int m, int c, int n)
{
    int t = a + c, lo = t > n ? t - n : 0, hi = t < m ? t : m;
    double lc = lgamma(m + 1.0) + lgamma(n + 1.0) - lgamma(m + n + 1.0) + lgamma(t + 1.0) + lgamma(m + n - t + 1.0);
    double p0 = lc - lgamma(a + 1.0) - lgamma(m - a + 1.0) - lgamma(c + 1.0) - lgamma(n - c + 1.0), p = 0.0;
    for (int x = lo; x <= hi; x++) {
        double px = lc - lgamma(x + 1.0) - lgamma(m - x + 1.0) - lgamma(t - x + 1.0) - lgamma(n - t + x + 1.0);
        if (px <= p0 + 1e-9)
            p += exp(px);
    }
    return fmin(p, 1.0);
}

/* The sensitivity table (returns whether it printed any row). */
