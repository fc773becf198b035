/*
 * accuracy.c -- what accuracy costs: the engine's errors against analytic
 * values and against a small-step reference, for each time step h = dt/t_c
 * and both contact-creation schemes (dust.h: dust_creation), with the CPU
 * cost per simulated microsecond.  bench/accuracy.sh drives it and
 * docs/accuracy.md shows the result.
 *
 *   bench_accuracy list  [--quick]
 *       the tasks, one per line, most expensive first (for xargs -P)
 *   bench_accuracy task  --raw DIR [--quick] WORDS...
 *       runs one task and writes its raw rows to DIR/<words joined by _>.csv
 *       (written to a temporary name and renamed, so a file that exists is
 *       complete and an interrupted table can be resumed)
 *   bench_accuracy table --raw DIR --out DIR [--quick] [--command TEXT] [--machine TEXT] [--revision TEXT]
 *       reads every .csv file of DIR, writes OUT/accuracy.csv and OUT/accuracy.md
 *
 * Tasks (docs/model.md section numbers; S = boundary | substep, H = h):
 *   pair S H D        head-on ice pair (§13.3), damping D = none or viscous
 *                     with zeta = 0.05.  The sticking threshold by bisection
 *                     at each touching phase p (initial gap v dt (10 + p),
 *                     touch at the fraction p of a step) against 5.9545 m/s
 *                     (none) or 8.968 m/s (viscous 0.05, §9 table).  For D =
 *                     none also the restitution coefficient at 6.5, 8 and
 *                     10 m/s against e = sqrt(1 - (5.9545/v)^2), every phase.
 *   cluster S H K     the energy balance E_tot of §12 without damping over
 *                     200 t_c of simulated time, sampled every t_c: K =
 *                     single, the 86-particle CPE cluster of
 *                     tests/physics/test_conservation.c (velocities ~0.5 m/s,
 *                     spins ~5e6 rad/s, no contact events); K = events, two
 *                     26-particle clusters meeting at 10 m/s (contacts are
 *                     created and deleted).  Row: max |E_tot(t) - E_tot(0)| /
 *                     E_kin(0).
 *   agg S H R V SEED  a collision of two CPE aggregates R_agg/r1 = R at V m/s
 *                     through the job API (set-up §15, stopping rule §16),
 *                     one thread: N_lar, f_gro, outcome class, energy drift,
 *                     simulated time and CPU seconds.
 *
 * Cost is CPU time of the process (CLOCK_PROCESS_CPUTIME_ID) of
 * single-threaded runs, not wall time: the machines are shared with other
 * jobs.  The cost per simulated microsecond of a (scheme, h) is the total CPU
 * time of its aggregate runs over their total simulated time; every
 * (scheme, h) runs the same set of collisions, so the ratios are fair.
 *
 * The table compares each aggregate run with the run of the same scheme,
 * size, velocity and seed at the smallest step (0.005), and states the
 * floor of that comparison: the two schemes at the smallest step compared
 * with each other (collisions of many particles are chaotic, so any change
 * of the trajectory changes individual outcomes).  It then applies the
 * rule of the default step (issue 5): the largest h at which, for this h
 * and every smaller one, the worst-phase threshold error stays under 1 %
 * (undamped and damped) and the outcome classes agree with the reference in
 * at least 95 % of the aggregate runs.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cluster_util.h"
#include "dust.h"

/* ------------------------------------------------------------ the plan */

#define N_SCHEMES 2
static const char *const scheme_names[N_SCHEMES] = {"boundary", "substep"};
static const dust_creation scheme_values[N_SCHEMES] = {DUST_CREATION_BOUNDARY, DUST_CREATION_SUBSTEP};

#define N_H 6
static const double h_list[N_H] = {0.005, 0.01, 0.02, 0.05, 0.1, 0.2};

#define V_STICK 5.9545      /* undamped two-particle threshold, m/s (§13.3) */
#define VISC_ZETA 0.05      /* the damped setting */
#define V_STICK_VISC 8.968  /* its threshold, m/s (§9 table) */
#define N_REST 3
static const double rest_v[N_REST] = {6.5, 8.0, 10.0};

#define CLUSTER_TIME_TC 200.0 /* simulated time of the cluster runs, t_c */

typedef struct plan {
    int quick;
    int n_phase;            /* uniform phases (k + 1/2)/n_phase, plus 0.001 and 0.999 */
    int n_r;                /* aggregate sizes R_agg / r1, each with seeds 1..n_seed[i] */
    double radius[4];
    int n_seed[4];
    int n_v;                /* velocities, m/s */
    double v[8];
} plan;

static plan plan_make(int quick)
{
    plan p;
    memset(&p, 0, sizeof p);
    p.quick = quick;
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

static int plan_phases(const plan *p, double *ph)
{
    int n = 0;
    ph[n++] = 0.001; /* touch just after a boundary: detected a whole step late */
    for (int k = 0; k < p->n_phase; k++)
        ph[n++] = (k + 0.5) / p->n_phase;
    ph[n++] = 0.999; /* touch just before a boundary */
    return n;
}

static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int scheme_index(const char *name)
{
    for (int s = 0; s < N_SCHEMES; s++)
        if (strcmp(name, scheme_names[s]) == 0)
            return s;
    return -1;
}

static int h_index(double h)
{
    for (int k = 0; k < N_H; k++)
        if (fabs(h - h_list[k]) < 1e-9)
            return k;
    return -1;
}

/* ------------------------------------------------------------ pair runs */

static dust_effects pair_effects(int damped)
{
    dust_effects e = dust_effects_default();
    if (damped) {
        snprintf(e.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "viscous");
        e.damping_ratio = VISC_ZETA;
    }
    return e;
}

/* One head-on collision at relative speed v with touching phase p: 1 when it
 * bounced (contact deleted; *e_rest = receding speed / v), 0 when it stuck
 * (turned from receding back to approaching while in contact, or still in
 * contact after 400 t_c), -1 on an engine error. */
static int pair_run(double v, double h, double p, dust_creation cr, const dust_effects *e, double *e_rest)
{
    dust_material ice = dust_material_ice();
    double dt = h * dust_time_unit(&ice), d = 2.0 * ice.radius + v * dt * (10.0 + p);
    dust_system sys;
    if (dust_system_alloc(&sys, 2, 0) != DUST_OK)
        return -1;
    sys.n_materials = 1;
    sys.materials[0] = ice;
    sys.x[0] = -0.5 * d;
    sys.x[3] = 0.5 * d;
    sys.v[0] = 0.5 * v;
    sys.v[3] = -0.5 * v;
    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = *e;
    sp.time_step = h;
    sp.threads = 1;
    sp.creation = cr;
    dust_sim *s = NULL;
    char err[256];
    dust_status st = dust_sim_new(&s, &sys, &sp, err, sizeof err);
    dust_system_free(&sys);
    if (st != DUST_OK) {
        fprintf(stderr, "pair: %s\n", err);
        return -1;
    }
    int64_t max_steps = 12 + (int64_t)(400.0 / h);
    int result = 0, receded = 0;
    for (int64_t n = 0; n < max_steps; n++) {
        if (dust_sim_step(s, 1, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "pair: %s\n", err);
            result = -1;
            break;
        }
        dust_counters c;
        dust_sim_counters(s, &c);
        const double *vel = dust_sim_velocities(s);
        double vr = vel[3] - vel[0]; /* > 0: receding */
        if (c.deleted > 0) {
            *e_rest = vr / v;
            result = 1;
            break;
        }
        if (c.contacts > 0) {
            if (vr > 0.0)
                receded = 1;
            else if (receded && vr < 0.0)
                break;
        }
    }
    dust_sim_destroy(&s);
    return result;
}

/* Threshold by bisection in [0.8, 1.25] v_ref (the worst-phase error at
 * h = 0.2 is about 9 %); NAN when the bracket does not hold. */
static double pair_threshold(double vref, double h, double p, dust_creation cr, const dust_effects *e)
{
    double lo = 0.8 * vref, hi = 1.25 * vref, er;
    if (pair_run(lo, h, p, cr, e, &er) != 0 || pair_run(hi, h, p, cr, e, &er) != 1)
        return NAN;
    for (int it = 0; it < 24; it++) { /* bracket / 2^24: 3e-8 relative */
        double mid = 0.5 * (lo + hi);
        int r = pair_run(mid, h, p, cr, e, &er);
        if (r < 0)
            return NAN;
        if (r)
            hi = mid;
        else
            lo = mid;
    }
    return 0.5 * (lo + hi);
}

static int task_pair(FILE *out, const plan *pl, int si, double h, const char *damping)
{
    int damped = strcmp(damping, "viscous") == 0;
    if (!damped && strcmp(damping, "none") != 0)
        return -1;
    dust_effects e = pair_effects(damped);
    double ph[32], vref = damped ? V_STICK_VISC : V_STICK;
    int np = plan_phases(pl, ph);
    for (int k = 0; k < np; k++) {
        double vt = pair_threshold(vref, h, ph[k], scheme_values[si], &e);
        fprintf(out, "thr,%s,%.17g,%s,%.17g,%.17g,%.17g\n", scheme_names[si], h, damping, ph[k], vt, vref);
    }
    if (!damped)
        for (int i = 0; i < N_REST; i++) {
            double eref = sqrt(1.0 - (V_STICK / rest_v[i]) * (V_STICK / rest_v[i]));
            for (int k = 0; k < np; k++) {
                double er = NAN;
                if (pair_run(rest_v[i], h, ph[k], scheme_values[si], &e, &er) != 1)
                    er = NAN;
                fprintf(out, "rest,%s,%.17g,%.17g,%.17g,%.17g,%.17g\n", scheme_names[si], h, rest_v[i], ph[k], er,
                        eref);
            }
        }
    return 0;
}

/* --------------------------------------------------------- cluster runs */

static int task_cluster(FILE *out, int si, double h, const char *kind)
{
    int events = strcmp(kind, "events") == 0;
    if (!events && strcmp(kind, "single") != 0)
        return -1;
    dust_system sys;
    /* the set-ups of tests/physics/test_conservation.c */
    if (events ? pu_two_clusters(&sys, 4.0, 5u, 0.5, 5e6, 10.0, 1e-7) : pu_cluster(&sys, 6.0, 3u, 0.5, 5e6))
        return -1;
    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = dust_effects_default();
    sp.time_step = h;
    sp.threads = 1;
    sp.creation = scheme_values[si];
    dust_sim *s = NULL;
    char err[256];
    double c0 = cpu_seconds();
    dust_status st = dust_sim_new(&s, &sys, &sp, err, sizeof err);
    dust_system_free(&sys);
    if (st != DUST_OK) {
        fprintf(stderr, "cluster: %s\n", err);
        return -1;
    }
    dust_energy e0, en;
    dust_sim_energy(s, &e0);
    double ekin0 = e0.kin_trans + e0.kin_rot, maxdev = 0.0;
    int64_t every = (int64_t)floor(1.0 / h + 0.5), total = (int64_t)floor(CLUSTER_TIME_TC / h + 0.5);
    for (int64_t n = 0; n < total; n += every) {
        if (dust_sim_step(s, every, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "cluster: %s\n", err);
            maxdev = NAN;
            break;
        }
        dust_sim_energy(s, &en);
        maxdev = fmax(maxdev, fabs(en.total - e0.total));
    }
    dust_counters c;
    dust_sim_counters(s, &c);
    fprintf(out, "clus,%s,%.17g,%s,%.17g,%.17g,%lld,%lld\n", scheme_names[si], h, kind, maxdev / ekin0,
            cpu_seconds() - c0, (long long)c.created, (long long)c.deleted);
    dust_sim_destroy(&s);
    return 0;
}

/* ------------------------------------------------------- aggregate runs */

static int task_agg(FILE *out, int si, double h, double radius, double v, unsigned seed)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.seed = seed;
    sc.collision.aggregate.radius_over_r1 = radius;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.time_step = h;
    sc.creation = scheme_values[si];
    char err[512];
    double c0 = cpu_seconds();
    dust_job *j = NULL;
    if (dust_job_new(&j, &sc, 1, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "agg: %s\n", err);
        return -1;
    }
    bool fin = false;
    while (!fin)
        if (dust_job_advance(j, 1 << 20, &fin, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "agg: %s\n", err);
            dust_job_destroy(&j);
            return -1;
        }
    dust_result r;
    if (dust_job_result(j, &r, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "agg: %s\n", err);
        dust_job_destroy(&j);
        return -1;
    }
    double cpu = cpu_seconds() - c0;
    double ekin0 = r.energy_initial.kin_trans + r.energy_initial.kin_rot;
    fprintf(out, "agg,%s,%.17g,%.17g,%.17g,%u,%zu,%zu,%.17g,%s,%s,%.17g,%lld,%.17g,%.17g\n", scheme_names[si], h,
            radius, v, seed, r.n_total, r.n_largest, r.f_gro, dust_outcome_name(r.outcome),
            dust_stop_reason_name(r.stopped_because), r.time, (long long)r.steps, cpu,
            (r.energy_final.total - r.energy_initial.total) / ekin0);
    dust_result_free(&r);
    dust_job_destroy(&j);
    return 0;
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

static int cmd_list(const plan *pl)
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
    qsort(t, (size_t)n, sizeof t[0], by_cost_desc);
    for (int i = 0; i < n; i++)
        printf("%s\n", t[i].text);
    return 0;
}

/* ---------------------------------------------------------------- task */

static int cmd_task(const plan *pl, const char *raw, int nw, char **w)
{
    if (nw < 3)
        return -1;
    int si = scheme_index(w[1]);
    double h = atof(w[2]);
    if (si < 0 || h_index(h) < 0) {
        fprintf(stderr, "task: unknown scheme '%s' or step '%s'\n", w[1], w[2]);
        return -1;
    }
    char name[256] = "", tmp[600], final_path[600];
    size_t n = 0;
    for (int i = 0; i < nw && n < sizeof name; i++)
        n += (size_t)snprintf(name + n, sizeof name - n, "%s%s", i ? "_" : "", w[i]);
    snprintf(final_path, sizeof final_path, "%s/%s.csv", raw, name);
    snprintf(tmp, sizeof tmp, "%s/.%s.tmp", raw, name);
    FILE *out = fopen(tmp, "w");
    if (!out) {
        fprintf(stderr, "task: cannot write %s: %s\n", tmp, strerror(errno));
        return -1;
    }
    int rc = -1;
    if (strcmp(w[0], "pair") == 0 && nw == 4)
        rc = task_pair(out, pl, si, h, w[3]);
    else if (strcmp(w[0], "cluster") == 0 && nw == 4)
        rc = task_cluster(out, si, h, w[3]);
    else if (strcmp(w[0], "agg") == 0 && nw == 6)
        rc = task_agg(out, si, h, atof(w[3]), atof(w[4]), (unsigned)atoi(w[5]));
    else
        fprintf(stderr, "task: unknown task '%s' with %d words\n", w[0], nw);
    if (fclose(out) != 0)
        rc = -1;
    if (rc == 0 && rename(tmp, final_path) != 0) {
        fprintf(stderr, "task: cannot rename %s: %s\n", tmp, strerror(errno));
        rc = -1;
    }
    if (rc != 0)
        remove(tmp);
    (void)pl;
    return rc;
}

/* --------------------------------------------------------------- table */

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

static cell cells[N_SCHEMES][N_H];

/* The aggregate run of a cell with this (R, v, seed), or NULL. */
static const agg_rec *agg_find(const cell *c, double radius, double v, unsigned seed)
{
    for (int i = 0; i < c->n_agg; i++)
        if (c->agg[i].radius == radius && c->agg[i].v == v && c->agg[i].seed == seed)
            return &c->agg[i];
    return NULL;
}

static int split(char *line, char **f, int cap)
{
    int n = 0;
    for (char *save = NULL, *tok = strtok_r(line, ",\n", &save); tok && n < cap; tok = strtok_r(NULL, ",\n", &save))
        f[n++] = tok;
    return n;
}

static void read_raw(const char *path)
{
    FILE *in = fopen(path, "r");
    if (!in) {
        fprintf(stderr, "table: cannot read %s\n", path);
        return;
    }
    char line[1024];
    while (fgets(line, sizeof line, in)) {
        char *f[20];
        int n = split(line, f, 20);
        if (n < 3)
            continue;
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
            a->n_total = (size_t)atoll(f[6]);
            a->n_largest = (size_t)atoll(f[7]);
            a->f_gro = atof(f[8]);
            snprintf(a->outcome, sizeof a->outcome, "%s", f[9]);
            snprintf(a->stopped, sizeof a->stopped, "%s", f[10]);
            a->time = atof(f[11]);
            a->cpu = atof(f[13]);
            a->edrift = atof(f[14]);
            a->set = 1;
        }
    }
    fclose(in);
}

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

static int outcome_same(const agg_rec *a, const agg_rec *b)
{
    return strcmp(a->outcome, b->outcome) == 0;
}

static row row_make(int si, int k)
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
static int rule_pick(const row *rows, int *first_fail, char *why, size_t cap)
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

/* A number for a table cell, "n/a" when it is not finite (the format stays a
 * literal at every use, so it is checked). */
#define FMT(buf, f, x) (isfinite(x) ? (snprintf((buf), sizeof(buf), (f), (x)), (const char *)(buf)) : "n/a")

static int cmd_table(const plan *pl, const char *raw, const char *outdir, const char *command, const char *machine,
                     const char *revision)
{
    DIR *dir = opendir(raw);
    if (!dir) {
        fprintf(stderr, "table: cannot open %s: %s\n", raw, strerror(errno));
        return -1;
    }
    char path[1024];
    int files = 0;
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            cells[s][k].clus[0] = cells[s][k].clus[1] = NAN;
    for (struct dirent *de = readdir(dir); de; de = readdir(dir)) {
        size_t len = strlen(de->d_name);
        if (de->d_name[0] == '.' || len < 5 || strcmp(de->d_name + len - 4, ".csv") != 0)
            continue;
        snprintf(path, sizeof path, "%s/%s", raw, de->d_name);
        read_raw(path);
        files++;
    }
    closedir(dir);
    if (!files) {
        fprintf(stderr, "table: no raw files in %s\n", raw);
        return -1;
    }

    /* the engine's current default step and scheme */
    dust_scene def = dust_scene_default();
    def.pair.relative_velocity = 1.0;
    char err[256];
    if (dust_scene_resolve(&def, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "table: %s\n", err);
        return -1;
    }
    int def_s = def.creation == DUST_CREATION_SUBSTEP ? 1 : 0, def_k = h_index(def.time_step);

    row rows[N_SCHEMES][N_H];
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            rows[s][k] = row_make(s, k);
    double cost_def = def_k >= 0 ? rows[def_s][def_k].cpu_per_us : NAN;
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            rows[s][k].cost_rel = rows[s][k].cpu_per_us / cost_def;

    /* the floor: the two schemes at the smallest step compared run by run */
    int floor_n = 0, floor_changed = 0;
    double floor_df = 0.0, floor_dfmax = 0.0;
    for (int i = 0; i < cells[0][0].n_agg; i++) {
        const agg_rec *a = &cells[0][0].agg[i], *b = agg_find(&cells[1][0], a->radius, a->v, a->seed);
        if (!b)
            continue;
        floor_n++;
        floor_changed += !outcome_same(a, b);
        floor_df += fabs(a->f_gro - b->f_gro);
        floor_dfmax = fmax(floor_dfmax, fabs(a->f_gro - b->f_gro));
    }

    /* CSV */
    snprintf(path, sizeof path, "%s/accuracy.csv", outdir);
    FILE *csv = fopen(path, "w");
    if (!csv) {
        fprintf(stderr, "table: cannot write %s\n", path);
        return -1;
    }
    fprintf(csv, "scheme,h,thr_worst_pct,thr_mean_pct,thr_mean_abs_pct,thr_visc_worst_pct,thr_visc_mean_pct,"
                 "thr_visc_mean_abs_pct,rest_6.5_worst,rest_8_worst,rest_10_worst,cluster_dev,cluster_events_dev,"
                 "agg_runs,agg_dnlar_mean,agg_dfgro_mean,agg_dfgro_max,agg_class_changed,agg_class_agree_pct,"
                 "agg_edrift_mean,cpu_s_per_us,cost_rel\n");
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            const row *r = &rows[s][k];
            fprintf(csv, "%s,%g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.6g,%d,%.6g,%.6g,"
                         "%.6g,%.6g\n",
                    scheme_names[s], h_list[k], r->thr_worst[0], r->thr_mean[0], r->thr_mabs[0], r->thr_worst[1],
                    r->thr_mean[1], r->thr_mabs[1], r->rest_worst[0], r->rest_worst[1], r->rest_worst[2], r->clus[0],
                    r->clus[1], r->agg_n, r->dnlar, r->dfgro_mean, r->dfgro_max, r->agg_changed, r->agree, r->edrift,
                    r->cpu_per_us, r->cost_rel);
        }
    fclose(csv);

    /* the rule */
    int pick[N_SCHEMES], fail[N_SCHEMES];
    char why[N_SCHEMES][400];
    for (int s = 0; s < N_SCHEMES; s++)
        pick[s] = rule_pick(rows[s], &fail[s], why[s], sizeof why[s]);
    int best_s = -1;
    for (int s = 0; s < N_SCHEMES; s++)
        if (pick[s] >= 0 && (best_s < 0 || rows[s][pick[s]].cpu_per_us < rows[best_s][pick[best_s]].cpu_per_us))
            best_s = s;

    /* Markdown */
    snprintf(path, sizeof path, "%s/accuracy.md", outdir);
    FILE *md = fopen(path, "w");
    if (!md) {
        fprintf(stderr, "table: cannot write %s\n", path);
        return -1;
    }
    char date[32];
    time_t now = time(NULL);
    strftime(date, sizeof date, "%Y-%m-%d", gmtime(&now));
    char b[12][40];
    fprintf(md, "# Accuracy against cost%s\n\n", pl->quick ? " (quick check, not the committed table)" : "");
    fprintf(md, "Generated on %s%s%s%s%s by\n\n    %s\n\n", date, machine[0] ? " on " : "", machine,
            revision[0] ? ", source at commit " : "", revision, command);
    fprintf(md,
            "(`bench/accuracy.c` measures, `bench/accuracy.sh` runs the tasks in parallel, writes this page, "
            "`accuracy.csv` and the plot `accuracy.png`.) Every number below is measured by that command; "
            "h = dt/t_c with t_c = 2.736e-10 s for ice (model.md §10). Two contact-creation schemes: "
            "`boundary` (the reference scheme of model.md §11: a contact exists from the step boundary at "
            "which it is detected) and `substep` (the first impulse of a new contact is corrected for the part "
            "of the step it already existed, `contact_creation` in the scene, dust.h `dust_creation`).\n\n");
    fprintf(md, "## Two-particle errors (model.md §13.3, §9)\n\n"
                "Head-on ice pair, touching phase p fixed by the initial gap v dt (10 + p). Threshold error = "
                "v_stick(measured)/v_stick(exact) - 1, by bisection to 3e-8, at %d phases: 0.001 (touch just "
                "after a step boundary), 0.999, and %d uniform phases (k + 1/2)/%d. *worst* = the largest "
                "|error| with its sign; *mean* = the average over the uniform phases (the bias); *mean abs* = "
                "the average |error| (the scatter a random touching phase gives). Undamped: against 5.9545 m/s "
                "(rounded to 5 digits: differences below about 0.001 %% are not resolved); "
                "damped (viscous, zeta = %.2f): against %.3f m/s (§9 table, itself converged to about 0.05 %%, "
                "so smaller differences there are not errors of this engine). Restitution: the largest "
                "|e - sqrt(1 - (5.9545/v)^2)| over the phases.\n\n",
            pl->n_phase + 2, pl->n_phase, pl->n_phase, VISC_ZETA, V_STICK_VISC);
    fprintf(md, "| scheme | h | threshold worst | mean | mean abs | damped worst | damped mean | "
                "e(6.5) worst | e(8) worst | e(10) worst |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            const row *r = &rows[s][k];
            fprintf(md, "| %s | %g | %s %% | %s %% | %s %% | %s %% | %s %% | %s | %s | %s |\n", scheme_names[s],
                    h_list[k], FMT(b[0], "%+.3f", r->thr_worst[0]), FMT(b[1], "%+.4f", r->thr_mean[0]),
                    FMT(b[2], "%.3f", r->thr_mabs[0]), FMT(b[3], "%+.3f", r->thr_worst[1]),
                    FMT(b[4], "%+.4f", r->thr_mean[1]), FMT(b[5], "%.4f", r->rest_worst[0]),
                    FMT(b[6], "%.4f", r->rest_worst[1]), FMT(b[7], "%.4f", r->rest_worst[2]));
        }
    int n_runs = 0;
    for (int ir = 0; ir < pl->n_r; ir++)
        n_runs += pl->n_v * pl->n_seed[ir];
    fprintf(md, "\n## Energy balance, aggregate outcomes and cost\n\n"
                "*cluster*: the largest |E_tot(t) - E_tot(0)|/E_kin(0) of the §12 balance over %.0f t_c, no "
                "damping: an 86-particle CPE cluster with random velocities (0.5 m/s) and spins, no contact "
                "events (*no events*), and two 26-particle clusters meeting at 10 m/s (*events*: contacts "
                "created and deleted). *aggregates*: %d head-on collisions of two equal CPE aggregates, "
                "phi = 0.4, no damping, the stopping rule of §16:",
            CLUSTER_TIME_TC, n_runs);
    for (int ir = 0; ir < pl->n_r; ir++)
        fprintf(md, "%s R_agg/r1 = %g (%d particles) with seeds 1..%d", ir ? ";" : "", pl->radius[ir],
                2 * (int)floor(0.4 * pow(pl->radius[ir], 3.0) + 0.5), pl->n_seed[ir]);
    fprintf(md, ", each at v = ");
    for (int i = 0; i < pl->n_v; i++)
        fprintf(md, "%s%g", i ? ", " : "", pl->v[i]);
    fprintf(md, " m/s. Each run is compared with the run of the "
                "same scheme, size, velocity and seed at h = 0.005: mean |dN_lar|/N, mean and largest |df_gro|, the "
                "runs whose outcome class (sticking / bouncing / fragmentation, §16) differs, and the mean "
                "|energy drift|/E_kin(0) of the runs themselves. *cost*: CPU seconds per simulated "
                "microsecond of these runs (one thread, CLOCK_PROCESS_CPUTIME_ID), and relative to the "
                "engine's default (h = %g, %s).\n\n",
            def.time_step, scheme_names[def_s]);
    fprintf(md, "| scheme | h | cluster, no events | cluster, events | mean dN_lar/N | mean df_gro | max df_gro | "
                "class changed | energy drift | CPU s per sim. us | cost vs default |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            const row *r = &rows[s][k];
            char cls[40];
            if (k == 0)
                snprintf(cls, sizeof cls, "(reference)");
            else
                snprintf(cls, sizeof cls, "%d of %d", r->agg_changed, r->agg_n);
            fprintf(md, "| %s | %g | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", scheme_names[s], h_list[k],
                    FMT(b[0], "%.2e", r->clus[0]), FMT(b[1], "%.2e", r->clus[1]),
                    k ? FMT(b[2], "%.4f", r->dnlar) : "-", k ? FMT(b[3], "%.4f", r->dfgro_mean) : "-",
                    k ? FMT(b[4], "%.3f", r->dfgro_max) : "-", cls, FMT(b[5], "%.2e", r->edrift),
                    FMT(b[6], "%.3g", r->cpu_per_us), FMT(b[7], "%.3g", r->cost_rel));
        }
    fprintf(md, "\nThe floor of the run-by-run comparison: the two schemes at h = 0.005, which differ only in "
                "the O(dt) creation impulse, give different outcome classes in %d of %d runs (mean |df_gro| "
                "%.4f, largest %.3f). Collisions of hundreds of particles are chaotic: any perturbation, "
                "even this small one, changes individual fragments, so per-run differences at or below this "
                "floor are not a convergence error.\n\n",
            floor_changed, floor_n, floor_n ? floor_df / floor_n : NAN, floor_dfmax);

    /* What the table shows, in numbers. */
    {
        int ks = def_k >= 0 ? def_k : 3; /* the default step, else 0.05 */
        const row *bd = &rows[0][ks], *sd = &rows[1][ks];
        /* cost per simulated us = a / h + b, least squares over the steps, per scheme */
        double fa[N_SCHEMES], fb[N_SCHEMES];
        for (int s = 0; s < N_SCHEMES; s++) {
            double sx = 0, sy = 0, sxx = 0, sxy = 0;
            int n = 0;
            for (int k = 0; k < N_H; k++) {
                double xk = 1.0 / h_list[k], yk = rows[s][k].cpu_per_us;
                if (!isfinite(yk))
                    continue;
                sx += xk;
                sy += yk;
                sxx += xk * xk;
                sxy += xk * yk;
                n++;
            }
            double den = n * sxx - sx * sx;
            fa[s] = n > 1 && den != 0.0 ? (n * sxy - sx * sy) / den : NAN;
            fb[s] = n > 1 ? (sy - fa[s] * sx) / n : NAN;
        }
        double dfmin = INFINITY, dfmax = 0.0;
        for (int s = 0; s < N_SCHEMES; s++)
            for (int k = 1; k < N_H; k++)
                if (isfinite(rows[s][k].dfgro_mean)) {
                    dfmin = fmin(dfmin, rows[s][k].dfgro_mean);
                    dfmax = fmax(dfmax, rows[s][k].dfgro_mean);
                }
        char changed[N_SCHEMES][80];
        for (int s = 0; s < N_SCHEMES; s++) {
            size_t n = 0;
            changed[s][0] = '\0';
            for (int k = 1; k < N_H && n < sizeof changed[s]; k++)
                n += (size_t)snprintf(changed[s] + n, sizeof changed[s] - n, "%s%d", k > 1 ? ", " : "",
                                      rows[s][k].agg_changed);
        }
        int damp_limit = -1; /* first h where the damped substep threshold reaches 1 % */
        for (int k = 0; k < N_H && damp_limit < 0; k++)
            if (!(fabs(rows[1][k].thr_worst[1]) < 1.0))
                damp_limit = k;
        fprintf(md, "## What the table shows\n\n");
        fprintf(md, "- **Contact creation.** At h = %g the worst-phase threshold error is %s %% with `substep` "
                    "creation against %s %% with `boundary`, at the same cost (%s against %s CPU s per simulated "
                    "us). The boundary error is first order in h and odd in the touching phase (mean over phases "
                    "about zero, mean |error| %s %%), as model.md §10 predicts; with the sub-step correction "
                    "the worst phase is off by %s %% at h = 0.1 and %s %% at h = 0.2.\n",
                h_list[ks], FMT(b[0], "%+.3f", sd->thr_worst[0]), FMT(b[1], "%+.3f", bd->thr_worst[0]),
                FMT(b[2], "%.3g", sd->cpu_per_us), FMT(b[3], "%.3g", bd->cpu_per_us),
                FMT(b[4], "%.2f", bd->thr_mabs[0]), FMT(b[5], "%+.3f", rows[1][N_H - 2].thr_worst[0]),
                FMT(b[6], "%+.3f", rows[1][N_H - 1].thr_worst[0]));
        fprintf(md, "- **Damping.** The damped threshold error grows linearly with h for both schemes (mean over "
                    "phases %s %% at h = %g, %s %% at h = 0.2): the damping force is evaluated with the half-step "
                    "velocities (model.md §9), a first-order error the creation scheme does not touch.",
                FMT(b[0], "%+.3f", sd->thr_mean[1]), h_list[ks], FMT(b[1], "%+.3f", rows[1][N_H - 1].thr_mean[1]));
        if (damp_limit >= 0)
            fprintf(md, " With `substep` its worst phase reaches 1 %% first, at h = %g (%+.3f %%).",
                    h_list[damp_limit], rows[1][damp_limit].thr_worst[1]);
        fprintf(md, "\n");
        fprintf(md, "- **Aggregate outcomes.** The mean |df_gro| against the h = 0.005 reference lies between "
                    "%.3f and %.3f at every step and for both schemes, the size of the floor (%.3f): per-run "
                    "outcomes of these collisions are set by their chaos, not by the step. The outcome class "
                    "changed in %s runs (`boundary`) and %s runs (`substep`) at h = 0.01, 0.02, 0.05, 0.1, "
                    "0.2: isolated runs near a class boundary.\n",
                dfmin, dfmax, floor_n ? floor_df / floor_n : NAN, changed[0], changed[1]);
        fprintf(md, "- **Energy balance.** Without contact events the §12 balance is second order (cluster: %s at "
                    "h = 0.01, %s at 0.02). In collisions it drifts by %s E_kin(0) at h = %g (%s at 0.2), "
                    "first order in h: contacts are created and broken at step boundaries (model.md §10). "
                    "The inelastic corrections are booked with the work of the step's trapezoid, the exact "
                    "drop of §8 minus the step's overshoot (core/sim_kernels.c); the §8 drop itself includes "
                    "(1/2) k |ds|^2 per correction that the motion never paid and made these collisions drift "
                    "by about 16 %% of E_kin(0) at h = 0.05 (measured before the change, source 0079d6b).\n",
                FMT(b[0], "%.2e", rows[1][1].clus[0]), FMT(b[1], "%.2e", rows[1][2].clus[0]),
                FMT(b[2], "%.3f", sd->edrift), h_list[ks], FMT(b[3], "%.2f", rows[1][N_H - 1].edrift));
        fprintf(md, "- **Cost.** A fit cost = a/h + b gives a = %s and b = %s CPU s per simulated us (`substep`): "
                    "b is the part that does not shrink with a larger step, the neighbour-list rebuilds and the "
                    "§16 outcome checks (both per simulated time) and the set-up. For these small, fast "
                    "collisions it is %s of the cost at h = %g, which is why going from h = 0.02 to 0.05 saves "
                    "a factor %s and not 2.5. For the study's large aggregates T_R = R_agg/v is hundreds of "
                    "times longer, the outcome checks are rare, b is mostly the neighbour rebuilds (a few per "
                    "cent of a step, docs/performance.md), and the saving comes close to 2.5.\n\n",
                FMT(b[0], "%.3g", fa[1]), FMT(b[1], "%.3g", fb[1]),
                isfinite(fb[1]) && isfinite(sd->cpu_per_us)
                    ? (snprintf(b[7], sizeof b[7], "%.0f %%", 100.0 * fb[1] / sd->cpu_per_us), b[7])
                    : "n/a",
                h_list[ks], FMT(b[8], "%.2f", rows[1][2].cpu_per_us / rows[1][3].cpu_per_us));
    }

    fprintf(md, "## The default step\n\n"
                "Rule (issue 5): the largest h at which the worst-phase sticking-threshold error stays under "
                "1 %% (undamped and damped) and the outcome classes agree with the h = 0.005 reference in at "
                "least 95 %% of the aggregate runs, for that h and every smaller one.\n\n");
    for (int s = 0; s < N_SCHEMES; s++) {
        if (pick[s] >= 0)
            fprintf(md, "- `%s`: h = %g passes (threshold worst %+.3f %% / %+.3f %% damped, classes agree in "
                        "%.0f %%, %s CPU s per simulated us)",
                    scheme_names[s], h_list[pick[s]], rows[s][pick[s]].thr_worst[0], rows[s][pick[s]].thr_worst[1],
                    rows[s][pick[s]].agree, FMT(b[0], "%.3g", rows[s][pick[s]].cpu_per_us));
        else
            fprintf(md, "- `%s`: no step passes", scheme_names[s]);
        if (fail[s] >= 0)
            fprintf(md, "; h = %g fails: %s.\n", h_list[fail[s]], why[s]);
        else
            fprintf(md, "; every measured step passes.\n");
    }
    if (best_s >= 0) {
        int ok = best_s == def_s && pick[best_s] == def_k;
        fprintf(md, "\nThe cheapest step that passes: **h = %g with `%s` creation**. The engine's default "
                    "(`SCENE_DEFAULT_H` and the creation default in core/scene.c) is h = %g with `%s` "
                    "creation%s\n",
                h_list[pick[best_s]], scheme_names[best_s], def.time_step, scheme_names[def_s],
                ok ? ": the rule's choice." : ": NOT the rule's choice for these numbers.");
    } else {
        fprintf(md, "\nNo (scheme, step) passes the rule with these numbers. The engine's default is h = %g with "
                    "`%s` creation.\n",
                def.time_step, scheme_names[def_s]);
    }
    fprintf(md, "\nAny scene may still set `time_step` to any value up to the stability limit (0.318 for ice "
                "with the full model; a larger step is refused with the limit in the message) and choose "
                "`contact_creation`.\n");
    fclose(md);
    fprintf(stderr, "table: %d raw files; wrote %s/accuracy.csv and %s/accuracy.md\n", files, outdir, outdir);
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            if (!rows[s][k].complete)
                fprintf(stderr, "table: %s h = %g is incomplete\n", scheme_names[s], h_list[k]);
    return 0;
}

/* ---------------------------------------------------------------- main */

static void usage(void)
{
    fprintf(stderr, "usage: bench_accuracy list [--quick]\n"
                    "       bench_accuracy task --raw DIR [--quick] pair|cluster|agg WORDS...\n"
                    "       bench_accuracy table --raw DIR --out DIR [--quick] [--command TEXT] "
                    "[--machine TEXT] [--revision TEXT]\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage();
        return 2;
    }
    const char *verb = argv[1], *raw = NULL, *outdir = NULL, *command = "bash bench/accuracy.sh", *machine = "", *revision = "";
    int quick = 0, nw = 0;
    char *words[16];
    for (int a = 2; a < argc; a++) {
        if (!strcmp(argv[a], "--quick"))
            quick = 1;
        else if (!strcmp(argv[a], "--raw") && a + 1 < argc)
            raw = argv[++a];
        else if (!strcmp(argv[a], "--out") && a + 1 < argc)
            outdir = argv[++a];
        else if (!strcmp(argv[a], "--command") && a + 1 < argc)
            command = argv[++a];
        else if (!strcmp(argv[a], "--machine") && a + 1 < argc)
            machine = argv[++a];
        else if (!strcmp(argv[a], "--revision") && a + 1 < argc)
            revision = argv[++a];
        else if (nw < 16)
            words[nw++] = argv[a];
    }
    plan pl = plan_make(quick);
    if (!strcmp(verb, "list") && nw == 0)
        return cmd_list(&pl) ? 1 : 0;
    if (!strcmp(verb, "task") && raw)
        return cmd_task(&pl, raw, nw, words) ? 1 : 0;
    if (!strcmp(verb, "table") && raw && outdir && nw == 0)
        return cmd_table(&pl, raw, outdir, command, machine, revision) ? 1 : 0;
    usage();
    return 2;
}
