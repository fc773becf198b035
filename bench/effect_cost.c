/*
 * effect_cost.c -- what each contact effect costs per step: the benchmark
 * scene of bench/throughput.c (two CPE aggregates R_agg/r1 = 30, 21 600
 * particles, v = 10 m/s head-on, h = 0.05) run with the effects switched on
 * one after the other:
 *     normal only (JKR)   + sliding   + rolling   + twisting (the full
 *     model)   + damping (viscous, zeta = 0.05)
 * Every variant steps the same initial system the same number of steps from
 * the start of the approach (the aggregates touch after about 370 steps), on
 * one thread.  Cost is the CPU time of the process
 * (CLOCK_PROCESS_CPUTIME_ID), not wall time, because the machines are
 * shared; each variant runs --reps times and the fastest repetition counts.
 *
 *   bench_effect_cost [--radius R] [--steps N] [--reps K]
 *
 * Prints a Markdown table: CPU time per step, ns per contact update
 * (existing contacts x steps), and both relative to normal only.  The
 * trajectories differ between variants (without tangential springs the
 * aggregates deform differently), so ns per contact update is the fair
 * per-contact comparison and the time per step the cost a scene pays.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dust.h"

static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct variant {
    const char *name;
    const char *sliding, *rolling, *twisting, *damping;
} variant;

static const variant variants[] = {
    {"normal only (JKR)", "none", "none", "none", "none"},
    {"+ sliding", "wada", "none", "none", "none"},
    {"+ rolling", "wada", "wada", "none", "none"},
    {"+ twisting (full model)", "wada", "wada", "wada", "none"},
    {"+ damping (viscous 0.05)", "wada", "wada", "wada", "viscous"},
};
#define N_VARIANTS (sizeof variants / sizeof variants[0])

typedef struct measure {
    double cpu;           /* s, fastest repetition */
    double contact_steps; /* existing contacts summed over the steps */
    long long created, deleted, builds;
} measure;

static int run_variant(const variant *va, const dust_system *sys, double h, long steps, measure *m)
{
    dust_effects e = dust_effects_default();
    snprintf(e.name[DUST_KIND_SLIDING], DUST_EFFECT_NAME_MAX, "%s", va->sliding);
    snprintf(e.name[DUST_KIND_ROLLING], DUST_EFFECT_NAME_MAX, "%s", va->rolling);
    snprintf(e.name[DUST_KIND_TWISTING], DUST_EFFECT_NAME_MAX, "%s", va->twisting);
    snprintf(e.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "%s", va->damping);
    e.damping_ratio = 0.05;
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = e;
    p.time_step = h;
    p.threads = 1;
    char err[512];
    dust_sim *s = NULL;
    if (dust_sim_new(&s, sys, &p, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "%s: %s\n", va->name, err);
        return -1;
    }
    double contact_steps = 0.0, c0 = cpu_seconds();
    const long chunk = 50;
    for (long done = 0; done < steps;) {
        long k = steps - done < chunk ? steps - done : chunk;
        dust_counters a, b;
        dust_sim_counters(s, &a);
        if (dust_sim_step(s, k, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "%s: %s\n", va->name, err);
            dust_sim_destroy(&s);
            return -1;
        }
        dust_sim_counters(s, &b);
        contact_steps += 0.5 * (double)(a.contacts + b.contacts) * (double)k;
        done += k;
    }
    double cpu = cpu_seconds() - c0;
    dust_counters c;
    dust_sim_counters(s, &c);
    if (m->cpu == 0.0 || cpu < m->cpu)
        m->cpu = cpu;
    m->contact_steps = contact_steps;
    m->created = c.created;
    m->deleted = c.deleted;
    m->builds = c.nlist_builds;
    dust_sim_destroy(&s);
    return 0;
}

int main(int argc, char **argv)
{
    double radius = 30.0, v = 10.0, h = 0.05;
    long steps = 2000;
    int reps = 2;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--radius") && a + 1 < argc)
            radius = atof(argv[++a]);
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc)
            steps = atol(argv[++a]);
        else if (!strcmp(argv[a], "--reps") && a + 1 < argc)
            reps = atoi(argv[++a]);
        else {
            fprintf(stderr, "usage: %s [--radius R] [--steps N] [--reps K]\n", argv[0]);
            return 2;
        }
    }
    if (steps < 1 || reps < 1) {
        fprintf(stderr, "--steps and --reps must be positive\n");
        return 2;
    }
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.seed = 1;
    sc.collision.aggregate.radius_over_r1 = radius;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.time_step = h;
    char err[512];
    if (dust_scene_resolve(&sc, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "scene: %s\n", err);
        return 1;
    }
    dust_system sys;
    dust_aggregate_report ra, rb;
    if (dust_collision_build(&sc, &sys, &ra, &rb, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "build: %s\n", err);
        return 1;
    }
    printf("scene: R_agg/r1 = %g, v = %g m/s, h = %g: %zu particles, %zu initial contacts; %ld steps, one "
           "thread, fastest of %d repetitions (CPU time)\n\n",
           radius, v, h, sys.n, sys.n_contacts, steps, reps);
    measure m[N_VARIANTS];
    memset(m, 0, sizeof m);
    for (int r = 0; r < reps; r++)
        for (size_t k = 0; k < N_VARIANTS; k++)
            if (run_variant(&variants[k], &sys, h, steps, &m[k]))
                return 1;
    printf("| effects | CPU ms per step | ns per contact update | per step vs normal only | per contact vs normal "
           "only | contacts created / deleted | neighbour builds |\n|---|---|---|---|---|---|---|\n");
    double step0 = m[0].cpu / (double)steps, ns0 = 1e9 * m[0].cpu / m[0].contact_steps;
    for (size_t k = 0; k < N_VARIANTS; k++) {
        double step = m[k].cpu / (double)steps, ns = 1e9 * m[k].cpu / m[k].contact_steps;
        printf("| %s | %.2f | %.1f | %.2f | %.2f | %lld / %lld | %lld |\n", variants[k].name, 1e3 * step, ns,
               step / step0, ns / ns0, m[k].created, m[k].deleted, m[k].builds);
    }
    printf("\nfull model / normal only: %.2fx per step, %.2fx per contact update\n", m[3].cpu / m[0].cpu,
           (m[3].cpu / m[3].contact_steps) / (m[0].cpu / m[0].contact_steps));
    dust_system_free(&sys);
    return 0;
}
