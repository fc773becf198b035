/*
 * raw.c -- bench_accuracy reads the raw CSV rows of the tasks back into
 * the cells of (scheme, h), the regime runs and the drift rows.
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

/* ---------------------------------------------------------- the stores */

cell cells[N_SCHEMES][N_H];

reg_rec regs[MAX_REG];
int n_regs;

drift_rec drifts[MAX_DRIFT];
int n_drifts;

/* The aggregate run of a cell with this (R, v, seed), or NULL. */
const agg_rec *agg_find(const cell *c, double radius, double v, unsigned seed)
{
    for (int i = 0; i < c->n_agg; i++)
        if (c->agg[i].radius == radius && c->agg[i].v == v && c->agg[i].seed == seed)
            return &c->agg[i];
    return NULL;
}

/* The fields of a collision row from N_total on (agg, reg and sen rows):
 * n_total, n_largest, f_gro, outcome, stopped, time, steps, cpu, edrift. */
static void read_run_fields(char **q, size_t *n_total, size_t *n_largest, double *f_gro, char *outcome, size_t olen,
                            char *stopped, size_t slen, double *time, double *cpu, double *edrift)
{
    *n_total = (size_t)atoll(q[0]);
    *n_largest = (size_t)atoll(q[1]);
    *f_gro = atof(q[2]);
    snprintf(outcome, olen, "%s", q[3]);
    snprintf(stopped, slen, "%s", q[4]);
    *time = atof(q[5]);
    *cpu = atof(q[7]);
    *edrift = atof(q[8]);
}

void read_raw(const char *path)
{
    FILE *in = fopen(path, "r");
    if (!in) {
        fprintf(stderr, "table: cannot read %s\n", path);
        return;
    }
    char line[1024];
    while (fgets(line, sizeof line, in)) {
        char *f[20];
        int n = bench_split(line, f, 20);
        if (n < 3)
            continue;
        int sen = strcmp(f[0], "sen") == 0;
        if ((sen ? n == 17 : strcmp(f[0], "reg") == 0 && n == 16) && n_regs < MAX_REG) {
            reg_rec *g = &regs[n_regs];
            g->si = scheme_index(f[1]);
            g->k = rh_index(atof(f[2]));
            if (g->si < 0 || g->k < 0)
                continue;
            g->radius = atof(f[3]);
            g->phi = atof(f[4]);
            g->v = atof(f[5]);
            g->seed = (unsigned)atoi(f[6]);
            g->kp = sen ? atoi(f[7]) : 0;
            read_run_fields(f + 7 + sen, &g->n_total, &g->n_largest, &g->f_gro, g->outcome, sizeof g->outcome,
                            g->stopped, sizeof g->stopped, &g->time, &g->cpu, &g->edrift);
            n_regs++;
            continue;
        }
        if (strcmp(f[0], "drift") == 0 && n == 16 && n_drifts < MAX_DRIFT) {
            drift_rec *d = &drifts[n_drifts];
            d->si = scheme_index(f[1]);
            if (d->si < 0)
                continue;
            d->h = atof(f[2]);
            d->radius = atof(f[3]);
            d->v = atof(f[4]);
            d->total = atof(f[6]);
            for (int q = 0; q < 3; q++) {
                d->net[q] = atof(f[7 + q]);
                d->mag[q] = atof(f[10 + q]);
                d->cnt[q] = atoll(f[13 + q]);
            }
            n_drifts++;
            continue;
        }
        int si = scheme_index(f[1]), k = h_index(atof(f[2]));
        if (si < 0 || k < 0)
            continue;
        cell *c = &cells[si][k];
        if (strcmp(f[0], "thr") == 0 && n == 7) {
            int d = strcmp(f[3], "viscous") == 0;
            if (c->n_thr[d] < MAX_PH) {
                c->thr_phase[d][c->n_thr[d]] = atof(f[4]);
                c->thr_err[d][c->n_thr[d]++] = atof(f[5]) / atof(f[6]) - 1.0;
            }
        } else if (strcmp(f[0], "rest") == 0 && n == 7) {
            for (int i = 0; i < N_REST; i++)
                if (fabs(atof(f[3]) - rest_v[i]) < 1e-9 && c->n_rest[i] < MAX_PH) {
                    c->rest_phase[i][c->n_rest[i]] = atof(f[4]);
                    c->rest_err[i][c->n_rest[i]++] = atof(f[5]) - atof(f[6]);
                }
        } else if (strcmp(f[0], "clus") == 0 && n == 8) {
            int ev = strcmp(f[3], "events") == 0;
            c->clus[ev] = atof(f[4]);
            c->clus_events[ev] = atoll(f[6]) + atoll(f[7]);
        } else if (strcmp(f[0], "agg") == 0 && n == 15 && c->n_agg < MAX_AGG) {
            agg_rec *a = &c->agg[c->n_agg++];
            a->radius = atof(f[3]);
            a->v = atof(f[4]);
            a->seed = (unsigned)atoi(f[5]);
            read_run_fields(f + 6, &a->n_total, &a->n_largest, &a->f_gro, a->outcome, sizeof a->outcome, a->stopped,
                            sizeof a->stopped, &a->time, &a->cpu, &a->edrift);
            a->set = 1;
        }
    }
    fclose(in);
}
