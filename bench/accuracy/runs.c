/*
 * runs.c -- bench_accuracy's experiments: the pair, cluster, aggregate,
 * drift, regime and sensitivity runs, and `task` (one task's raw rows to
 * RAW/<words>.csv, written to a temporary name and renamed).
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

/* ---------------------------------------------------------------- task */

int cmd_task(const plan *pl, const char *raw, int nw, char **w)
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
