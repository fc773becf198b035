/*
 * accuracy.h -- what the files of bench_accuracy (bench/accuracy/) share:
 * the plan's constants and tables, the raw records and their stores, the
 * derived rows, and the functions one file calls in another.  For these
 * files only.
 */
#ifndef DUST_BENCH_ACCURACY_H
#define DUST_BENCH_ACCURACY_H

#include <stddef.h>
#include <stdio.h>

#include "bench_util.h"
#include "cluster_util.h"
#include "dust.h"

/* ------------------------------------------------------------ the plan */

#define N_SCHEMES 2
#define N_H 6
#define V_STICK 5.9545      /* undamped two-particle threshold, m/s (§13.3) */
#define VISC_ZETA 0.05      /* the damped setting */
#define V_STICK_VISC 8.968  /* its threshold, m/s (§9 table) */
#define N_REST 3
#define CLUSTER_TIME_TC 200.0 /* simulated time of the cluster runs, t_c */
#define N_RH 4
#define N_SENS_CASES 2 /* rows of sens_full */

typedef struct regime_case {
    double radius, phi, v;
    unsigned seed;
} regime_case;

#define SENS_EPS 1e-4
typedef struct sens_case {
    regime_case c;
    int n;
} sens_case;

typedef struct plan {
    int quick;
    int no_regime;          /* skip the regime section's tasks (list) */
    int n_reg;
    const regime_case *reg;
    int n_phase;            /* uniform phases (k + 1/2)/n_phase, plus 0.001 and 0.999 */
    int n_r;                /* aggregate sizes R_agg / r1, each with seeds 1..n_seed[i] */
    double radius[4];
    int n_seed[4];
    int n_v;                /* velocities, m/s */
    double v[8];
} plan;

extern const char *const scheme_names[N_SCHEMES];
extern const dust_creation scheme_values[N_SCHEMES];
extern const double h_list[N_H];
extern const double rest_v[N_REST];
extern const double rh_list[N_RH];
extern const sens_case sens_full[N_SENS_CASES];

/* --------------------------------------------------------- raw records */

#define MAX_AGG 64
#define MAX_PH 40

typedef struct agg_rec {
    double radius, v;
    unsigned seed;
    size_t n_total, n_largest;
    double f_gro, time, cpu, edrift;
    char outcome[16], stopped[16];
    int set;
} agg_rec;

typedef struct cell {
    int n_thr[2];
    double thr_err[2][MAX_PH], thr_phase[2][MAX_PH]; /* relative error, signed; [damped] */
    int n_rest[N_REST];
    double rest_err[N_REST][MAX_PH], rest_phase[N_REST][MAX_PH];
    double clus[2];             /* [events] max deviation / E_kin(0); NAN when absent */
    long long clus_events[2];
    agg_rec agg[MAX_AGG];
    int n_agg;
} cell;

/* Regime runs and drift rows (issue 12). */
typedef struct reg_rec {
    int si, k; /* scheme, index into rh_list */
    double radius, phi, v;
    unsigned seed;
    int kp; /* 0: the regime run; > 0: sensitivity copy kp */
    size_t n_total, n_largest;
    double f_gro, time, cpu, edrift;
    char outcome[16], stopped[16];
} reg_rec;
#define MAX_REG 512

typedef struct drift_rec {
    int si;
    double h, radius, v;
    double total, net[3], mag[3];
    long long cnt[3];
} drift_rec;
#define MAX_DRIFT 64

extern cell cells[N_SCHEMES][N_H];
extern reg_rec regs[MAX_REG];
extern int n_regs;
extern drift_rec drifts[MAX_DRIFT];
extern int n_drifts;

/* ---------------------------------------------------------------- rows */

/* Derived figures of one (scheme, h). */
typedef struct row {
    double thr_worst[2], thr_mean[2], thr_mabs[2]; /* percent; worst = largest |err| with its sign */
    double rest_worst[N_REST];                       /* largest |e - e_exact| */
    double clus[2];
    long long clus_events[2];
    int agg_n, agg_changed;
    double dnlar, dfgro_mean, dfgro_max, agree, edrift, cpu_per_us, cost_rel;
    int n_decided;
    int complete;
} row;

typedef struct reg_row {
    int n, compared, agree, decided;
    double dfgro_mean, dfgro_max;
    double bed_cpu, bed_sim, big_cpu, big_sim; /* s */
} reg_row;

typedef struct sens_row {
    int n, stick;
    double fgro_mean;
    char classes[40];
} sens_row;

/* A number for a table cell, "n/a" when it is not finite (the format stays a
 * literal at every use, so it is checked). */
#define FMT(buf, f, x) (isfinite(x) ? (snprintf((buf), sizeof(buf), (f), (x)), (const char *)(buf)) : "n/a")

/* plan.c */
plan plan_make(int quick);
int plan_phases(const plan *p, double *ph);
int scheme_index(const char *name);
int h_index(double h);
int rh_index(double h);
int regime_runs(int si, int k, double radius);
int regime_ref_k(double radius);
int sens_runs(int si, int k, double radius);
int cmd_list(const plan *pl);

/* runs.c */
int cmd_task(const plan *pl, const char *raw, int nw, char **w);

/* raw.c */
const agg_rec *agg_find(const cell *c, double radius, double v, unsigned seed);
void read_raw(const char *path);

/* stats.c */
int outcome_same(const agg_rec *a, const agg_rec *b);
row row_make(int si, int k);
int rule_pick(const row *rows, int *first_fail, char *why, size_t cap);
const reg_rec *reg_find(int si, int k, double radius, double phi, double v, unsigned seed);
reg_row reg_row_make(const plan *pl, int si, int k);
const char *outcome_short(const char *o);
sens_row sens_row_make(int si, int k, const regime_case *rc, int n_copies);
const sens_case *sens_of(const regime_case *rc);
int sens_finer_both(const regime_case *rc, int def_k);
double fisher_p(int a, int m, int c, int n);

/* table.c */
int cmd_table(const plan *pl, const char *raw, const char *outdir, const char *command, const char *machine,
              const char *revision);

#endif /* DUST_BENCH_ACCURACY_H */
