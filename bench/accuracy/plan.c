/*
 * plan.c -- bench_accuracy's plan: the schemes, steps, velocities and
 * cases of every task, their indices, and `list` (the tasks, most
 * expensive first).  The tasks themselves: main.c's header.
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

/* ------------------------------------------------------------ the plan */

const char *const scheme_names[N_SCHEMES] = {"boundary", "substep"};
const dust_creation scheme_values[N_SCHEMES] = {DUST_CREATION_BOUNDARY, DUST_CREATION_SUBSTEP};

const double h_list[N_H] = {0.005, 0.01, 0.02, 0.05, 0.1, 0.2};

const double rest_v[N_REST] = {6.5, 8.0, 10.0};

/* The study's regime (issue 12): steps and cases.  Every case runs with
 * `substep` and `boundary` creation at every step, but the R_agg/r1 = 30
 * cases (the most expensive runs of the table) with `substep` from
 * h = 0.025 up and `boundary` at h = 0.05 only (regime_runs); the reference
 * is `substep` at the smallest step a case runs. */
const double rh_list[N_RH] = {0.0125, 0.025, 0.05, 0.1};

static const regime_case regime_full[] = {
    {12, 0.55, 5, 1}, {12, 0.60, 5, 1}, {12, 0.65, 5, 1}, {12, 0.60, 10, 1},
    {12, 0.65, 10, 2}, {14, 0.60, 10, 1}, {30, 0.40, 10, 1}, {30, 0.40, 5, 1},
};
static const regime_case regime_quick[] = {{8, 0.65, 10, 1}, {8, 0.55, 10, 1}};

/* The sensitivity runs: the regime cases whose class differed between
 * steps in the table of 2026-12-17 (R_agg/r1 = 14 at the default step,
 * R_agg/r1 = 30 at 5 m/s with `boundary` and at h = 0.1), each with n
 * perturbed copies at the steps its runs used (fewer copies for the
 * expensive one).  Relative velocity change per copy: 1e-4.  A change of
 * 1e-12 was tried first and changed nothing (two copies of the R_agg/r1 =
 * 30 case at its reference step: the same N_lar and decision time, the
 * energy drift equal to 4e-9 of itself): at these speeds the trajectories
 * hardly diverge, so a case's class is set by perturbations of the size of
 * the step's error, and that is the size the copies use. */
const sens_case sens_full[N_SENS_CASES] = {{{14, 0.60, 10, 1}, 8}, {{30, 0.40, 5, 1}, 3}};

plan plan_make(int quick)
{
    plan p;
    memset(&p, 0, sizeof p);
    p.quick = quick;
    p.reg = quick ? regime_quick : regime_full;
    p.n_reg = quick ? (int)(sizeof regime_quick / sizeof regime_quick[0])
                    : (int)(sizeof regime_full / sizeof regime_full[0]);
    if (quick) {
        p.n_phase = 4;
        p.n_r = 1;
        p.radius[0] = 8;
        p.n_seed[0] = 1;
        p.n_v = 2;
        p.v[0] = 40;
        p.v[1] = 100;
    } else {
        p.n_phase = 16;
        p.n_r = 2;
        p.radius[0] = 10; /* 800 particles */
        p.n_seed[0] = 4;
        p.radius[1] = 12; /* 1382 particles */
        p.n_seed[1] = 2;
        p.n_v = 5;
        for (int i = 0; i < 5; i++)
            p.v[i] = 20.0 * (i + 1); /* 20, 40, 60, 80, 100 m/s: sticking to bouncing (R_agg/r1 = 10) */
    }
    return p;
}

int plan_phases(const plan *p, double *ph)
{
    int n = 0;
    ph[n++] = 0.001; /* touch just after a boundary: detected a whole step late */
    for (int k = 0; k < p->n_phase; k++)
        ph[n++] = (k + 0.5) / p->n_phase;
    ph[n++] = 0.999; /* touch just before a boundary */
    return n;
}

int scheme_index(const char *name)
{
    for (int s = 0; s < N_SCHEMES; s++)
        if (strcmp(name, scheme_names[s]) == 0)
            return s;
    return -1;
}

int h_index(double h)
{
    for (int k = 0; k < N_H; k++)
        if (fabs(h - h_list[k]) < 1e-9)
            return k;
    return -1;
}

int rh_index(double h)
{
    for (int k = 0; k < N_RH; k++)
        if (fabs(h - rh_list[k]) < 1e-9)
            return k;
    return -1;
}

/* Whether the regime table runs (scheme, h) for a case of this radius:
 * every one for the bed; for the R_agg/r1 >= 30 case, whose runs are the
 * most expensive of the table, `substep` from h = 0.025 up and `boundary`
 * at the default step only. */
int regime_runs(int si, int k, double radius)
{
    if (radius < 30)
        return 1;
    return si == 1 ? k >= 1 : fabs(rh_list[k] - 0.05) < 1e-9;
}

/* The reference step of a case: the smallest h it runs with `substep`. */
int regime_ref_k(double radius)
{
    for (int k = 0; k < N_RH; k++)
        if (regime_runs(1, k, radius))
            return k;
    return 0;
}

/* Whether the sensitivity runs copy (scheme, h) of a case: `substep` at
 * every step the case runs, `boundary` at the default step. */
int sens_runs(int si, int k, double radius)
{
    return regime_runs(si, k, radius) && (si == 1 || fabs(rh_list[k] - 0.05) < 1e-9);
}

/* ---------------------------------------------------------------- list */

typedef struct task_line {
    double cost; /* estimate, for the order */
    char text[96];
} task_line;

static int by_cost_desc(const void *a, const void *b)
{
    double ca = ((const task_line *)a)->cost, cb = ((const task_line *)b)->cost;
    return (ca < cb) - (ca > cb);
}

int cmd_list(const plan *pl)
{
    static task_line t[2048];
    int n = 0;
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            double h = h_list[k];
            snprintf(t[n].text, sizeof t[n].text, "pair %s %g none", scheme_names[s], h);
            t[n++].cost = 0.02 / h;
            snprintf(t[n].text, sizeof t[n].text, "pair %s %g viscous", scheme_names[s], h);
            t[n++].cost = 0.01 / h;
            snprintf(t[n].text, sizeof t[n].text, "cluster %s %g single", scheme_names[s], h);
            t[n++].cost = 0.005 / h;
            snprintf(t[n].text, sizeof t[n].text, "cluster %s %g events", scheme_names[s], h);
            t[n++].cost = 0.003 / h;
            for (int ir = 0; ir < pl->n_r; ir++)
                for (int iv = 0; iv < pl->n_v; iv++)
                    for (int sd = 1; sd <= pl->n_seed[ir]; sd++) {
                        double rr = pl->radius[ir] / 10.0;
                        snprintf(t[n].text, sizeof t[n].text, "agg %s %g %g %g %d", scheme_names[s], h,
                                 pl->radius[ir], pl->v[iv], sd);
                        /* particles ~ R^3, steps ~ (t_touch + a few R_agg / v) / dt */
                        t[n++].cost = 0.07 * rr * rr * rr * (1.0 / h) * (rr * 20.0 / pl->v[iv] + 1.0);
                    }
        }
    /* where the energy drift comes from (R_agg/r1 = 10, or 8 quick) */
    {
        static const double dv_full[3] = {5, 20, 100}, dv_quick[2] = {20, 100};
        const double *dv = pl->quick ? dv_quick : dv_full, dr = pl->quick ? 8 : 10;
        int ndv = pl->quick ? 2 : 3;
        static const double dh[3] = {0.025, 0.05, 0.1};
        for (int sc = 0; sc < N_SCHEMES; sc++)
            for (int k = 0; k < 3; k++)
                for (int iv = 0; iv < ndv; iv++) {
                    snprintf(t[n].text, sizeof t[n].text, "drift %s %g %g %g 1", scheme_names[sc], dh[k], dr, dv[iv]);
                    t[n++].cost = 0.14 * pow(dr / 10.0, 3.0) / dh[k] * (dr * 20.0 / dv[iv] + 1.0);
                }
    }
    if (!pl->no_regime)
        for (int c = 0; c < pl->n_reg; c++) {
            const regime_case *rc = &pl->reg[c];
            for (int sc = 0; sc < N_SCHEMES; sc++)
                for (int k = 0; k < N_RH; k++) {
                    if (!regime_runs(sc, k, rc->radius))
                        continue;
                    double rr = rc->radius / 10.0;
                    snprintf(t[n].text, sizeof t[n].text, "regime %s %g %g %g %g %u", scheme_names[sc], rh_list[k],
                             rc->radius, rc->phi, rc->v, rc->seed);
                    /* particles ~ phi R^3; steps ~ 3 T_R / dt */
                    t[n++].cost = 0.07 * rr * rr * rr * rc->phi / 0.4 * (1.0 / rh_list[k]) * (rr * 30.0 / rc->v + 1.0);
                }
        }
    if (!pl->no_regime && !pl->quick)
        for (size_t c = 0; c < sizeof sens_full / sizeof sens_full[0]; c++) {
            const regime_case *rc = &sens_full[c].c;
            for (int sc = 0; sc < N_SCHEMES; sc++)
                for (int k = 0; k < N_RH; k++) {
                    if (!sens_runs(sc, k, rc->radius))
                        continue;
                    double rr = rc->radius / 10.0;
                    for (int kp = 1; kp <= sens_full[c].n; kp++) {
                        snprintf(t[n].text, sizeof t[n].text, "sens %s %g %g %g %g %u %d", scheme_names[sc],
                                 rh_list[k], rc->radius, rc->phi, rc->v, rc->seed, kp);
                        t[n++].cost =
                            0.07 * rr * rr * rr * rc->phi / 0.4 * (1.0 / rh_list[k]) * (rr * 30.0 / rc->v + 1.0);
                    }
                }
        }
    qsort(t, (size_t)n, sizeof t[0], by_cost_desc);
    for (int i = 0; i < n; i++)
        printf("%s\n", t[i].text);
    return 0;
}
