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
 *   drift S H R V SEED  the same collision (phi = 0.4) stepped one step at a
 *                     time with the §12 balance evaluated after every step:
 *                     the change of E_tot split by the kind of step -- steps
 *                     in which a contact was created or deleted, steps with
 *                     inelastic corrections but no contact event, and the
 *                     others -- to say where the collision's drift comes
 *                     from.  Runs to the stopping rule's decision
 *                     (R_agg/r1 = 10 at 5, 20, 100 m/s; h = 0.025, 0.05, 0.1).
 *   regime S H R PHI V SEED  the study's regime (issue 12): a head-on
 *                     collision of CPE aggregates with filling factor PHI
 *                     (sticking, bouncing or near the boundary), the default
 *                     stopping rule, h in {0.0125, 0.025, 0.05, 0.1}; row as
 *                     agg plus PHI.  Each run is compared with the same case
 *                     at the case's smallest step with `substep` creation
 *                     (0.0125; 0.025 for the R_agg/r1 = 30 cases, regime_runs).
 *   sens S H R PHI V SEED K  a regime case whose class differed between
 *                     steps, run again with the velocity V (1 + K 1e-4),
 *                     K = 1..n: a change of the size of the default step's
 *                     own error on the two-particle sticking threshold
 *                     (0.012 %).  If the class changes under it at the
 *                     reference step too, the case sits on the sticking/
 *                     bouncing boundary within the step's error, and one
 *                     run's class there cannot tell steps apart; the
 *                     section compares the sticking fraction of the n + 1
 *                     runs (K = 0 is the regime run) between steps.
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
#include "bench_util.h"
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

/* The study's regime (issue 12): steps and cases.  Every case runs with
 * `substep` and `boundary` creation at every step, but the R_agg/r1 = 30
 * cases (the most expensive runs of the table) with `substep` from
 * h = 0.025 up and `boundary` at h = 0.05 only (regime_runs); the reference
 * is `substep` at the smallest step a case runs. */
#define N_RH 4
static const double rh_list[N_RH] = {0.0125, 0.025, 0.05, 0.1};

typedef struct regime_case {
    double radius, phi, v;
    unsigned seed;
} regime_case;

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
#define SENS_EPS 1e-4
typedef struct sens_case {
    regime_case c;
    int n;
} sens_case;
static const sens_case sens_full[] = {{{14, 0.60, 10, 1}, 8}, {{30, 0.40, 5, 1}, 3}};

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

static plan plan_make(int quick)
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

static int plan_phases(const plan *p, double *ph)
{
    int n = 0;
    ph[n++] = 0.001; /* touch just after a boundary: detected a whole step late */
    for (int k = 0; k < p->n_phase; k++)
        ph[n++] = (k + 0.5) / p->n_phase;
    ph[n++] = 0.999; /* touch just before a boundary */
    return n;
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

static int rh_index(double h)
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
static int regime_runs(int si, int k, double radius)
{
    if (radius < 30)
        return 1;
    return si == 1 ? k >= 1 : fabs(rh_list[k] - 0.05) < 1e-9;
}

/* The reference step of a case: the smallest h it runs with `substep`. */
static int regime_ref_k(double radius)
{
    for (int k = 0; k < N_RH; k++)
        if (regime_runs(1, k, radius))
            return k;
    return 0;
}

/* Whether the sensitivity runs copy (scheme, h) of a case: `substep` at
 * every step the case runs, `boundary` at the default step. */
static int sens_runs(int si, int k, double radius)
{
    return regime_runs(si, k, radius) && (si == 1 || fabs(rh_list[k] - 0.05) < 1e-9);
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
    double c0 = bench_cpu_seconds();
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
            bench_cpu_seconds() - c0, (long long)c.created, (long long)c.deleted);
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
    double c0 = bench_cpu_seconds();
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
    double cpu = bench_cpu_seconds() - c0;
    double ekin0 = r.energy_initial.kin_trans + r.energy_initial.kin_rot;
    fprintf(out, "agg,%s,%.17g,%.17g,%.17g,%u,%zu,%zu,%.17g,%s,%s,%.17g,%lld,%.17g,%.17g\n", scheme_names[si], h,
            radius, v, seed, r.n_total, r.n_largest, r.f_gro, dust_outcome_name(r.outcome),
            dust_stop_reason_name(r.stopped_because), r.time, (long long)r.steps, cpu,
            (r.energy_final.total - r.energy_initial.total) / ekin0);
    dust_result_free(&r);
    dust_job_destroy(&j);
    return 0;
}

static dust_scene collision_scene(int si, double h, double radius, double phi, double v, unsigned seed)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.seed = seed;
    sc.collision.aggregate.radius_over_r1 = radius;
    sc.collision.aggregate.filling_factor = phi;
    sc.time_step = h;
    sc.creation = scheme_values[si];
    return sc;
}

/* A regime run; kp > 0: the sensitivity copy kp (velocity v (1 + kp SENS_EPS)),
 * written as a "sen" row with kp after the seed. */
static int task_regime(FILE *out, int si, double h, double radius, double phi, double v, unsigned seed, int kp)
{
    dust_scene sc = collision_scene(si, h, radius, phi, v * (1.0 + kp * SENS_EPS), seed);
    char err[512];
    double c0 = bench_cpu_seconds();
    dust_job *j = NULL;
    if (dust_job_new(&j, &sc, 1, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "regime: %s\n", err);
        return -1;
    }
    bool fin = false;
    while (!fin)
        if (dust_job_advance(j, 1 << 20, &fin, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "regime: %s\n", err);
            dust_job_destroy(&j);
            return -1;
        }
    dust_result r;
    if (dust_job_result(j, &r, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "regime: %s\n", err);
        dust_job_destroy(&j);
        return -1;
    }
    double cpu = bench_cpu_seconds() - c0;
    double ekin0 = r.energy_initial.kin_trans + r.energy_initial.kin_rot;
    char kps[24] = "";
    if (kp > 0)
        snprintf(kps, sizeof kps, ",%d", kp);
    fprintf(out, "%s,%s,%.17g,%.17g,%.17g,%.17g,%u%s,%zu,%zu,%.17g,%s,%s,%.17g,%lld,%.17g,%.17g\n",
            kp > 0 ? "sen" : "reg", scheme_names[si], h, radius, phi, v, seed, kps, r.n_total, r.n_largest, r.f_gro,
            dust_outcome_name(r.outcome),
            dust_stop_reason_name(r.stopped_because), r.time, (long long)r.steps, cpu,
            (r.energy_final.total - r.energy_initial.total) / ekin0);
    dust_result_free(&r);
    dust_job_destroy(&j);
    return 0;
}

/* Where a collision's energy drift comes from: E_tot after every step,
 * its change booked to the kind of step (0: a contact created or deleted,
 * 1: inelastic corrections only, 2: neither).  Row: the net and absolute
 * sums per kind over E_kin(0), the step counts, and the total drift. */
static int task_drift(FILE *out, int si, double h, double radius, double v, unsigned seed)
{
    dust_scene sc = collision_scene(si, h, radius, 0.4, v, seed);
    char err[512];
    dust_job *j = NULL;
    if (dust_job_new(&j, &sc, 1, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "drift: %s\n", err);
        return -1;
    }
    const dust_sim *s = dust_job_sim(j);
    dust_energy e;
    dust_counters c;
    dust_sim_energy(s, &e);
    dust_sim_counters(s, &c);
    double ekin0 = e.kin_trans + e.kin_rot, e0 = e.total, prev = e.total;
    int64_t ev = c.created + c.deleted, inel = c.inel_sliding + c.inel_rolling + c.inel_twisting;
    double net[3] = {0, 0, 0}, mag[3] = {0, 0, 0};
    long long cnt[3] = {0, 0, 0};
    bool fin = false;
    while (!fin) {
        if (dust_job_advance(j, 1, &fin, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "drift: %s\n", err);
            dust_job_destroy(&j);
            return -1;
        }
        dust_sim_energy(s, &e);
        dust_sim_counters(s, &c);
        int64_t ev2 = c.created + c.deleted, inel2 = c.inel_sliding + c.inel_rolling + c.inel_twisting;
        int kind = ev2 != ev ? 0 : inel2 != inel ? 1 : 2;
        net[kind] += e.total - prev;
        mag[kind] += fabs(e.total - prev);
        cnt[kind]++;
        prev = e.total;
        ev = ev2;
        inel = inel2;
    }
    fprintf(out, "drift,%s,%.17g,%.17g,%.17g,%u,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%lld,%lld,%lld\n",
            scheme_names[si], h, radius, v, seed, (prev - e0) / ekin0, net[0] / ekin0, net[1] / ekin0,
            net[2] / ekin0, mag[0] / ekin0, mag[1] / ekin0, mag[2] / ekin0, cnt[0], cnt[1], cnt[2]);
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

/* ---------------------------------------------------------------- task */

static int cmd_task(const plan *pl, const char *raw, int nw, char **w)
{
    if (nw < 3)
        return -1;
    int si = scheme_index(w[1]);
    double h = atof(w[2]);
    int sens = strcmp(w[0], "sens") == 0, drift = strcmp(w[0], "drift") == 0;
    int regime = sens || strcmp(w[0], "regime") == 0;
    if (si < 0 || (regime ? rh_index(h) : drift ? (h > 0.0 && h <= 0.2 ? 0 : -1) : h_index(h)) < 0) {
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
    else if (drift && nw == 6)
        rc = task_drift(out, si, h, atof(w[3]), atof(w[4]), (unsigned)atoi(w[5]));
    else if (regime && !sens && nw == 7)
        rc = task_regime(out, si, h, atof(w[3]), atof(w[4]), atof(w[5]), (unsigned)atoi(w[6]), 0);
    else if (sens && nw == 8 && atoi(w[7]) > 0)
        rc = task_regime(out, si, h, atof(w[3]), atof(w[4]), atof(w[5]), (unsigned)atoi(w[6]), atoi(w[7]));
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
static reg_rec regs[MAX_REG];
static int n_regs;

typedef struct drift_rec {
    int si;
    double h, radius, v;
    double total, net[3], mag[3];
    long long cnt[3];
} drift_rec;
#define MAX_DRIFT 64
static drift_rec drifts[MAX_DRIFT];
static int n_drifts;

/* The aggregate run of a cell with this (R, v, seed), or NULL. */
static const agg_rec *agg_find(const cell *c, double radius, double v, unsigned seed)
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

static const reg_rec *reg_find(int si, int k, double radius, double phi, double v, unsigned seed)
{
    return reg_find_copy(si, k, radius, phi, v, seed, 0);
}

/* Per-(scheme, step) figures of the regime runs against the reference
 * (substep at the smallest step); bed = cases below R_agg/r1 = 30. */
typedef struct reg_row {
    int n, compared, agree, decided;
    double dfgro_mean, dfgro_max;
    double bed_cpu, bed_sim, big_cpu, big_sim; /* s */
} reg_row;

static reg_row reg_row_make(const plan *pl, int si, int k)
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

static const char *outcome_short(const char *o)
{
    return !strcmp(o, "sticking") ? "S" : !strcmp(o, "bouncing") ? "B" : !strcmp(o, "fragmentation") ? "F" : "?";
}

/* The runs (K = 0 and the sensitivity copies) of a case at (scheme, h):
 * how many, how many stick, their mean f_gro, and their classes in K
 * order as letters. */
typedef struct sens_row {
    int n, stick;
    double fgro_mean;
    char classes[40];
} sens_row;

static sens_row sens_row_make(int si, int k, const regime_case *rc, int n_copies)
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
static const sens_case *sens_of(const regime_case *rc)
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
static int sens_finer_both(const regime_case *rc, int def_k)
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
static double fisher_p(int a, int m, int c, int n)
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
static int sens_section(FILE *md, const plan *pl)
{
    int any = 0;
    char b[2][40];
    for (int c = 0; c < pl->n_reg && !pl->quick; c++) {
        const sens_case *sc = sens_of(&pl->reg[c]);
        if (!sc)
            continue;
        for (int si = 0; si < N_SCHEMES; si++)
            for (int k = 0; k < N_RH; k++) {
                if (!sens_runs(si, k, sc->c.radius))
                    continue;
                sens_row r = sens_row_make(si, k, &sc->c, sc->n);
                if (r.n < 2)
                    continue;
                if (!any)
                    fprintf(md, "\n### One run's class near the boundary\n\n"
                                "The class of a collision near the sticking/bouncing boundary can change with "
                                "a small perturbation, not only with the step. The cases whose class differed "
                                "between steps above were run again at their steps with the velocity changed "
                                "by a relative K x %g (K = 1..n; K = 0 is the run above), the size of the "
                                "default step's own error on the two-particle sticking threshold (0.012 %%, "
                                "above; a change of 1e-12 changed nothing, bench/accuracy.c): where the "
                                "steps finer than the default themselves give both classes, the case sits on the "
                                "boundary within their own differences, one run's class there cannot tell steps "
                                "apart, and the sticking fraction of the runs is what can be compared between "
                                "steps. *classes*: K = 0, 1, ..., n (S sticking, "
                                "B bouncing, F fragmentation).\n\n"
                                "| case | scheme | h | runs | sticking | mean f_gro | classes |\n"
                                "|---|---|---|---|---|---|---|\n",
                            SENS_EPS);
                any = 1;
                fprintf(md, "| R_agg/r1 = %g, phi = %g, %g m/s, seed %u | %s | %g%s | %d | %d of %d | %s | %s |\n",
                        sc->c.radius, sc->c.phi, sc->c.v, sc->c.seed, scheme_names[si], rh_list[k],
                        si == 1 && k == regime_ref_k(sc->c.radius) ? " (reference)" : "", r.n, r.stick, r.n,
                        FMT(b[0], "%.3f", r.fgro_mean), r.classes);
            }
    }
    return any;
}

/* The regime section; returns whether the default (substep, h = 0.05)
 * passes its rule (every compared class as the reference, and mean
 * |df_gro| no larger than the floor or 0.05 whichever is larger); -1 when
 * there are no regime rows. */
static int regime_section(FILE *md, const plan *pl, const char *outdir, int def_s, double def_h)
{
    if (!n_regs)
        return -1;
    char path[1024], b[8][40];
    snprintf(path, sizeof path, "%s/accuracy_regime.csv", outdir);
    FILE *csv = fopen(path, "w");
    if (csv) {
        fprintf(csv, "scheme,h,radius,phi,v,seed,perturbation,n_total,n_largest,f_gro,outcome,stopped,time,cpu_s,"
                     "edrift\n");
        for (int i = 0; i < n_regs; i++) {
            const reg_rec *g = &regs[i];
            fprintf(csv, "%s,%g,%g,%g,%g,%u,%d,%zu,%zu,%.6g,%s,%s,%.6g,%.6g,%.6g\n", scheme_names[g->si],
                    rh_list[g->k], g->radius, g->phi, g->v, g->seed, g->kp, g->n_total, g->n_largest, g->f_gro,
                    g->outcome, g->stopped, g->time, g->cpu, g->edrift);
        }
        fclose(csv);
    }
    int def_k = rh_index(def_h);
    reg_row rows[N_SCHEMES][N_RH];
    for (int sc = 0; sc < N_SCHEMES; sc++)
        for (int k = 0; k < N_RH; k++)
            rows[sc][k] = reg_row_make(pl, sc, k);
    double cost_def = def_k >= 0 && rows[def_s][def_k].bed_sim > 0
                          ? rows[def_s][def_k].bed_cpu / (rows[def_s][def_k].bed_sim * 1e6)
                          : NAN;
    fprintf(md, "\n## Sticking and bouncing collisions (the study's regime)\n\n"
                "The table above was measured on R_agg/r1 = 10-12 aggregates at 20-100 m/s, where collisions "
                "fragment. The study lives at R_agg/r1 = 30-70 and 1-10 m/s, where the question is sticking or "
                "bouncing. *regime*: head-on collisions of two equal CPE aggregates, no damping, the default "
                "stopping rule (docs/stopping.md), at h = 0.0125, 0.025, 0.05, 0.1 with both creation schemes: "
                "dense aggregates that bounce, stick or sit near the boundary (from the bouncing bed of "
                "docs/stopping.md) and collisions of the study itself");
    int n_large = 0;
    for (int c = 0; c < pl->n_reg; c++)
        if (pl->reg[c].radius >= 30)
            fprintf(md, "%sR_agg/r1 = %g, phi = %g, %g m/s, seed %u, %d particles", n_large++ ? "; " : " (",
                    pl->reg[c].radius, pl->reg[c].phi, pl->reg[c].v, pl->reg[c].seed,
                    2 * (int)floor(pl->reg[c].phi * pow(pl->reg[c].radius, 3.0) + 0.5));
    if (n_large)
        fprintf(md, ")");
    fprintf(md, ". Every run is compared with the same case at h = %g with `substep` creation (the "
                "reference): the outcome class (S sticking, B bouncing, F fragmentation) and |df_gro|. *floor*: "
                "`boundary` at h = %g against the reference, the difference the creation impulse alone makes at "
                "the smallest step. *cost*: CPU seconds per simulated microsecond (one thread), for the bed and "
                "for the large cases (R_agg/r1 >= 30) separately, and the bed's relative to the default (h = %g, %s).",
            rh_list[0], rh_list[0], def_h, scheme_names[def_s]);
    for (int c = 0; c < pl->n_reg; c++)
        if (pl->reg[c].radius >= 30) {
            fprintf(md, " The large cases run `substep` at h =");
            for (int k = 0, first = 1; k < N_RH; k++)
                if (regime_runs(1, k, pl->reg[c].radius)) {
                    fprintf(md, "%s %g", first ? "" : ",", rh_list[k]);
                    first = 0;
                }
            fprintf(md, " and `boundary` at h =");
            for (int k = 0, first = 1; k < N_RH; k++)
                if (regime_runs(0, k, pl->reg[c].radius)) {
                    fprintf(md, "%s %g", first ? "" : ",", rh_list[k]);
                    first = 0;
                }
            fprintf(md, " only (their runs are the most expensive of the table; %d particles, the study's "
                        "smallest size); their reference is `substep` at h = %g, the check at h/2 that docs/model.md "
                        "§10 recommends.",
                    2 * (int)floor(pl->reg[c].phi * pow(pl->reg[c].radius, 3.0) + 0.5),
                    rh_list[regime_ref_k(pl->reg[c].radius)]);
            break;
        }
    fprintf(md, "\n\n| scheme | h | runs | class as reference | mean df_gro | max df_gro | decided | bed: CPU s per "
                "sim. us | cost vs default | large cases: CPU s per sim. us |\n"
                "|---|---|---|---|---|---|---|---|---|---|\n");
    for (int sc = 0; sc < N_SCHEMES; sc++)
        for (int k = 0; k < N_RH; k++) {
            const reg_row *r = &rows[sc][k];
            if (!r->n)
                continue;
            char cls[40];
            if (sc == 1 && k == 0)
                snprintf(cls, sizeof cls, "(reference)");
            else if (sc == 0 && k == 0)
                snprintf(cls, sizeof cls, "%d of %d (floor)", r->agree, r->compared);
            else
                snprintf(cls, sizeof cls, "%d of %d", r->agree, r->compared);
            double bed = r->bed_sim > 0 ? r->bed_cpu / (r->bed_sim * 1e6) : NAN;
            double big = r->big_sim > 0 ? r->big_cpu / (r->big_sim * 1e6) : NAN;
            fprintf(md, "| %s | %g | %d | %s | %s | %s | %d of %d | %s | %s | %s |\n", scheme_names[sc], rh_list[k],
                    r->n, cls, (sc == 1 && k == 0) ? "-" : FMT(b[0], "%.4f", r->dfgro_mean),
                    (sc == 1 && k == 0) ? "-" : FMT(b[1], "%.3f", r->dfgro_max), r->decided, r->n,
                    FMT(b[2], "%.3g", bed), FMT(b[3], "%.3g", bed / cost_def), FMT(b[4], "%.3g", big));
        }
    /* per case */
    fprintf(md, "\nf_gro and class of every run (`*`: class differs from the reference):\n\n| case | N |");
    for (int sc = 0; sc < N_SCHEMES; sc++)
        for (int k = 0; k < N_RH; k++)
            fprintf(md, " %s %g |", scheme_names[sc], rh_list[k]);
    fprintf(md, "\n|---|---|");
    for (int q = 0; q < N_SCHEMES * N_RH; q++)
        fprintf(md, "---|");
    fprintf(md, "\n");
    for (int c = 0; c < pl->n_reg; c++) {
        const regime_case *rc = &pl->reg[c];
        const reg_rec *ref = reg_find(1, regime_ref_k(rc->radius), rc->radius, rc->phi, rc->v, rc->seed);
        size_t ntot = 0;
        for (int i = 0; i < n_regs; i++)
            if (regs[i].radius == rc->radius && regs[i].phi == rc->phi && regs[i].v == rc->v &&
                regs[i].seed == rc->seed)
                ntot = regs[i].n_total;
        fprintf(md, "| R_agg/r1 = %g, phi = %g, %g m/s, seed %u | %zu |", rc->radius, rc->phi, rc->v, rc->seed, ntot);
        for (int sc = 0; sc < N_SCHEMES; sc++)
            for (int k = 0; k < N_RH; k++) {
                const reg_rec *g = reg_find(sc, k, rc->radius, rc->phi, rc->v, rc->seed);
                if (!g)
                    fprintf(md, " - |");
                else
                    fprintf(md, " %.3f %s%s |", g->f_gro, outcome_short(g->outcome),
                            ref && strcmp(g->outcome, ref->outcome) != 0 ? "*" : "");
            }
        fprintf(md, "\n");
    }
    sens_section(md, pl);
    /* the verdict */
    const reg_row *fl = &rows[0][0];
    int pass = -1;
    if (def_k >= 0 && rows[def_s][def_k].compared > 0) {
        const reg_row *d = &rows[def_s][def_k];
        double lim = fmax(isfinite(fl->dfgro_mean) ? fl->dfgro_mean : 0.0, 0.05);
        pass = d->agree == d->compared && d->dfgro_mean <= lim;
        /* the class differences at the default, and how many of them are
         * in cases whose finer steps give both classes */
        int n_diff = 0, n_boundary = 0;
        for (int c = 0; c < pl->n_reg; c++) {
            const regime_case *rc = &pl->reg[c];
            const reg_rec *g = reg_find(def_s, def_k, rc->radius, rc->phi, rc->v, rc->seed);
            const reg_rec *ref = reg_find(1, regime_ref_k(rc->radius), rc->radius, rc->phi, rc->v, rc->seed);
            if (!g || !ref || g == ref || strcmp(g->outcome, ref->outcome) == 0)
                continue;
            n_diff++;
            n_boundary += sens_finer_both(rc, def_k) == 1;
        }
        fprintf(md, "\n**The default step in this regime.** Rule 1 (run by run): at the default (h = %g, `%s`) every "
                    "run's class is the reference's and the mean |df_gro| is no larger than the floor's or 0.05, "
                    "whichever is larger. Measured: class as the reference in %d of %d runs, mean |df_gro| %s, "
                    "largest %s (floor: %s of %s classes, mean %s): %s\n",
                def_h, scheme_names[def_s], d->agree, d->compared, FMT(b[0], "%.4f", d->dfgro_mean),
                FMT(b[1], "%.3f", d->dfgro_max),
                fl->compared ? (snprintf(b[2], sizeof b[2], "%d", fl->agree), b[2]) : "n/a",
                fl->compared ? (snprintf(b[3], sizeof b[3], "%d", fl->compared), b[3]) : "n/a",
                FMT(b[4], "%.4f", fl->dfgro_mean), pass ? "passed." : "not passed.");
        if (!pass && n_diff > 0) {
            fprintf(md, "\nRule 2 (near the boundary), for when rule 1 fails: every class difference at the default "
                        "is in a case whose `substep` runs at the steps finer than the default (the reference "
                        "included, with the copies above) themselves give both classes, and in each such case the "
                        "default's sticking fraction over its runs does not differ from the reference's by "
                        "Fisher's exact test at p < 0.05. Measured: %d of %d class difference%s in such cases",
                    n_boundary, n_diff, n_diff == 1 ? "" : "s");
            int ok = n_boundary == n_diff;
            for (int c = 0; c < pl->n_reg; c++) {
                const regime_case *rc = &pl->reg[c];
                const sens_case *sc = sens_of(rc);
                if (!sc || sens_finer_both(rc, def_k) != 1)
                    continue;
                sens_row rd = sens_row_make(def_s, def_k, rc, sc->n);
                sens_row rr = sens_row_make(1, regime_ref_k(rc->radius), rc, sc->n);
                if (rd.n < 1 || rr.n < 1)
                    continue;
                double pf = fisher_p(rd.stick, rd.n, rr.stick, rr.n);
                ok = ok && pf >= 0.05;
                fprintf(md, "; R_agg/r1 = %g, phi = %g, %g m/s: the default sticks in %d of %d runs, the reference "
                            "(h = %g) in %d of %d (p = %.2f)",
                        rc->radius, rc->phi, rc->v, rd.stick, rd.n, rh_list[regime_ref_k(rc->radius)], rr.stick, rr.n,
                        pf);
            }
            fprintf(md, ": %s\n", ok ? "passed." : "not passed.");
            if (ok)
                fprintf(md, "\nThe default passes rule 2: it stays. With a handful of runs per case this shows "
                            "no bias of the default's sticking fraction; it cannot exclude one smaller than that "
                            "resolution (a few tenths). A study's f_gro,mean averages over several aggregates "
                            "per point, which is what such cases need at any step.\n");
            else
                fprintf(md, "\nThe default does NOT pass with these numbers.\n");
            pass = ok;
        } else {
            fprintf(md, "\n%s\n", pass ? "The default passes: it stays." : "The default does NOT pass with these numbers.");
        }
    }
    return pass;
}

/* The drift section; *share_contact receives, at the default step and
 * scheme, the share of the summed |net drift| that falls in steps with a
 * contact event, *mean_def the mean |drift| there. */
static void drift_section(FILE *md, int def_s, double def_h, double *share_contact, double *mean_def, double *order)
{
    *share_contact = *mean_def = *order = NAN;
    if (!n_drifts)
        return;
    char b[8][40];
    fprintf(md, "\n### Where a collision's energy drift comes from\n\n"
                "*drift*: collisions of R_agg/r1 = %g aggregates (phi = 0.4, seed 1) stepped one step at a time "
                "with the §12 balance evaluated after every step, to the stopping rule's decision. The change of "
                "E_tot is booked to the kind of step: steps in which a contact was created or deleted "
                "(*contact*), steps with inelastic corrections but no contact event (*inelastic*), and the rest "
                "(*other*); each as the net sum over E_kin(0), with the share of the steps.\n\n"
                "| scheme | h | v (m/s) | drift | contact | inelastic | other | steps: contact / inelastic / other |\n"
                "|---|---|---|---|---|---|---|---|\n",
            drifts[0].radius);
    /* in the order scheme, h, v */
    int idx[MAX_DRIFT];
    for (int i = 0; i < n_drifts; i++)
        idx[i] = i;
    for (int i = 0; i < n_drifts; i++)
        for (int k = i + 1; k < n_drifts; k++) {
            const drift_rec *a = &drifts[idx[i]], *c = &drifts[idx[k]];
            int swap = c->si < a->si || (c->si == a->si && (c->h < a->h || (c->h == a->h && c->v < a->v)));
            if (swap) {
                int t = idx[i];
                idx[i] = idx[k];
                idx[k] = t;
            }
        }
    double sum_c = 0, sum_all = 0, sum_d = 0, sum_half = 0;
    int nd = 0, nh = 0;
    for (int q = 0; q < n_drifts; q++) {
        const drift_rec *d = &drifts[idx[q]];
        long long tot = d->cnt[0] + d->cnt[1] + d->cnt[2];
        fprintf(md, "| %s | %g | %g | %s | %s | %s | %s | %.1f %% / %.1f %% / %.1f %% |\n", scheme_names[d->si], d->h,
                d->v, FMT(b[0], "%+.2e", d->total), FMT(b[1], "%+.2e", d->net[0]), FMT(b[2], "%+.2e", d->net[1]),
                FMT(b[3], "%+.2e", d->net[2]), 100.0 * d->cnt[0] / tot, 100.0 * d->cnt[1] / tot,
                100.0 * d->cnt[2] / tot);
        if (d->si == def_s && fabs(d->h - def_h) < 1e-9) {
            sum_c += fabs(d->net[0]);
            sum_all += fabs(d->net[0]) + fabs(d->net[1]) + fabs(d->net[2]);
            sum_d += fabs(d->total);
            nd++;
        }
        if (d->si == def_s && fabs(d->h - 0.5 * def_h) < 1e-9) {
            sum_half += fabs(d->total);
            nh++;
        }
    }
    if (nd) {
        *share_contact = sum_all > 0 ? sum_c / sum_all : NAN;
        *mean_def = sum_d / nd;
    }
    if (nd && nh == nd && sum_half > 0)
        *order = log(sum_d / sum_half) / log(2.0);
}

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
        double d_share, d_mean, d_order;
        drift_section(md, def_s, def.time_step, &d_share, &d_mean, &d_order);
        fprintf(md, "\n## What the table shows\n\n");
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
                    "h = 0.01, %s at 0.02). In collisions it drifts by %s E_kin(0) on average at h = %g (%s at "
                    "0.2), first order in h. The drift table above says where it comes from: at h = %g with "
                    "`%s` creation %s of the summed |net change| falls in the steps in which a contact is created "
                    "or deleted (docs/model.md §10: contacts appear and break at step boundaries), and the drift "
                    "changes by a factor 2^%s when h is halved. It is not the booking of the inelastic "
                    "corrections: they are booked with the work of the step's trapezoid, the exact drop of §8 "
                    "minus the step's overshoot (core/sim_kernels.c); the §8 drop itself includes (1/2) k |ds|^2 "
                    "per correction that the motion never paid and made these collisions drift by about 16 %% "
                    "of E_kin(0) at h = 0.05 (measured before the change, source 0079d6b). result.json's "
                    "inelastic and damping energies are that trapezoid work (proto/result.h).\n",
                FMT(b[0], "%.2e", rows[1][1].clus[0]), FMT(b[1], "%.2e", rows[1][2].clus[0]),
                FMT(b[2], "%.3f", sd->edrift), h_list[ks], FMT(b[3], "%.2f", rows[1][N_H - 1].edrift),
                def.time_step, scheme_names[def_s],
                isfinite(d_share) ? (snprintf(b[9], sizeof b[9], "%.0f %%", 100.0 * d_share), b[9]) : "n/a",
                FMT(b[10], "%.2f", d_order));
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
    regime_section(md, pl, outdir, def_s, def.time_step);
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
                    "       bench_accuracy task --raw DIR [--quick] pair|cluster|agg|drift|regime|sens WORDS...\n"
                    "       bench_accuracy table --raw DIR --out DIR [--quick] [--command TEXT] "
                    "[--machine TEXT] [--revision TEXT]\n");
}

int main(int argc, char **argv)
{
    bench_args a = bench_parse(argc, argv, "bash bench/accuracy.sh");
    plan pl = plan_make(a.quick);
    pl.no_regime = a.no_regime;
    if (!strcmp(a.verb, "list") && a.nw == 0)
        return cmd_list(&pl) ? 1 : 0;
    if (!strcmp(a.verb, "task") && a.raw)
        return cmd_task(&pl, a.raw, a.nw, a.words) ? 1 : 0;
    if (!strcmp(a.verb, "table") && a.raw && a.outdir && a.nw == 0)
        return cmd_table(&pl, a.raw, a.outdir, a.command, a.machine, a.revision) ? 1 : 0;
    usage();
    return 2;
}
