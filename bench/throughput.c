/*
 * throughput.c -- engine throughput on the collision scene of the target
 * study's smallest size: R_agg/r1 = 30 (2 x 10800 particles), v = 10 m/s,
 * dt = 0.05 t_c, full model (JKR, sliding, rolling, twisting), no damping.
 *
 * Prints particle-steps per second and contact updates per second (existing
 * contacts x steps) for each thread count, and checks that every thread
 * count ends in bitwise the same state.
 *
 *   bench_throughput [--radius R] [--steps N] [--threads 1,2] [--effects full|normal]
 *
 * The steps are taken from the start of the approach; with the default gap
 * of 0.5 r1 the aggregates touch after about 370 steps, so use --steps 2000
 * or more to include the impact.
 */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dust.h"

/* FNV-1a over the particle state: equal prints mean bitwise equal states. */
static uint64_t state_hash(const dust_sim *s)
{
    uint64_t h = 0xcbf29ce484222325ull;
    const double *arr[3] = {dust_sim_positions(s), dust_sim_velocities(s), dust_sim_spins(s)};
    for (int a = 0; a < 3; a++) {
        const unsigned char *p = (const unsigned char *)arr[a];
        for (size_t k = 0; k < 3 * dust_sim_n(s) * sizeof(double); k++) {
            h ^= p[k];
            h *= 0x100000001b3ull;
        }
    }
    return h;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    double radius = 30, v = 10, h = 0.05;
    long steps = 1000;
    char threads_list[64] = "1,2";
    const char *effects = "full";
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--radius") && a + 1 < argc)
            radius = atof(argv[++a]);
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc)
            steps = atol(argv[++a]);
        else if (!strcmp(argv[a], "--threads") && a + 1 < argc)
            snprintf(threads_list, sizeof threads_list, "%s", argv[++a]);
        else if (!strcmp(argv[a], "--effects") && a + 1 < argc)
            effects = argv[++a];
        else if (!strcmp(argv[a], "--velocity") && a + 1 < argc)
            v = atof(argv[++a]);
        else {
            fprintf(stderr, "usage: %s [--radius R] [--velocity V] [--steps N] [--threads 1,2] "
                            "[--effects full|normal]\n", argv[0]);
            return 2;
        }
    }
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.impact_parameter = 0.0;
    sc.collision.seed = 1;
    sc.collision.aggregate.radius_over_r1 = radius;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.collision.aggregate.spacing = DUST_SPACING_EQUILIBRIUM;
    sc.time_step = h;
    if (!strcmp(effects, "normal")) {
        strcpy(sc.effects.name[DUST_KIND_SLIDING], "none");
        strcpy(sc.effects.name[DUST_KIND_ROLLING], "none");
        strcpy(sc.effects.name[DUST_KIND_TWISTING], "none");
    }
    char err[512];
    if (dust_scene_resolve(&sc, err, sizeof err)) {
        fprintf(stderr, "scene: %s\n", err);
        return 1;
    }
    dust_system sys;
    dust_cpe_report ra, rb;
    double t0 = now();
    if (dust_collision_build(&sc, &sys, &ra, &rb, err, sizeof err)) {
        fprintf(stderr, "build: %s\n", err);
        return 1;
    }
    printf("scene: R_agg/r1 = %g, v = %g m/s, h = %g, effects %s: %zu particles, %zu initial contacts "
           "(built in %.2f s)\n",
           radius, v, h, effects, sys.n, sys.n_contacts, now() - t0);
    printf("%-8s %-10s %-12s %-16s %-16s %-10s\n", "threads", "steps", "wall_s", "particle_steps/s",
           "contact_upd/s", "ns/contact");
    double *ref = NULL;
    char *save = NULL;
    for (char *tok = strtok_r(threads_list, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int th = atoi(tok);
        dust_sim_params p = {.effects = sc.effects, .time_step = sc.time_step, .threads = th, .skin = 0};
        dust_sim *s;
        if (dust_sim_new(&s, &sys, &p, err, sizeof err)) {
            fprintf(stderr, "sim: %s\n", err);
            return 1;
        }
        double contact_steps = 0;
        long chunk = 50, done = 0;
        double w0 = now();
        while (done < steps) {
            long k = steps - done < chunk ? steps - done : chunk;
            dust_counters c0;
            dust_sim_counters(s, &c0);
            if (dust_sim_step(s, k, err, sizeof err)) {
                fprintf(stderr, "step: %s\n", err);
                return 1;
            }
            dust_counters c1;
            dust_sim_counters(s, &c1);
            contact_steps += 0.5 * (double)(c0.contacts + c1.contacts) * (double)k;
            done += k;
        }
        double wall = now() - w0;
        dust_counters c;
        dust_sim_counters(s, &c);
        printf("%-8d %-10ld %-12.3f %-16.4g %-16.4g %-10.1f\n", th, steps, wall, (double)sys.n * (double)steps / wall,
               contact_steps / wall, 1e9 * wall / contact_steps);
        const double *x = dust_sim_positions(s);
        if (!ref) {
            ref = malloc(3 * sys.n * sizeof *ref);
            memcpy(ref, x, 3 * sys.n * sizeof *ref);
        } else {
            printf("         state bitwise equal to the first run: %s\n",
                   memcmp(ref, x, 3 * sys.n * sizeof *ref) ? "NO" : "yes");
        }
        printf("         state hash %016llx\n", (unsigned long long)state_hash(s));
        printf("         contacts %lld, created %lld, deleted %lld, neighbour builds %lld\n", (long long)c.contacts,
               (long long)c.created, (long long)c.deleted, (long long)c.nlist_builds);
        dust_sim_destroy(&s);
    }
    free(ref);
    dust_system_free(&sys);
    return 0;
}
