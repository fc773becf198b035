/*
 * cpe.c -- CPE aggregate statistics and build time (docs/model.md §14): for each
 * R_agg/r1 and seed, the particle and contact counts, the coordination
 * number (overall and interior), connected components and the build time.
 *
 *   bench_cpe [--radii 30,40,50,60,70] [--seeds 4] [--phi 0.4] [--touching]
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, strtok_r */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dust.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    char radii[128] = "30,40,50,60,70";
    int seeds = 4;
    double phi = 0.4;
    dust_spacing spacing = DUST_SPACING_EQUILIBRIUM;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--radii") && a + 1 < argc)
            snprintf(radii, sizeof radii, "%s", argv[++a]);
        else if (!strcmp(argv[a], "--seeds") && a + 1 < argc)
            seeds = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--phi") && a + 1 < argc)
            phi = atof(argv[++a]);
        else if (!strcmp(argv[a], "--touching"))
            spacing = DUST_SPACING_TOUCHING;
        else {
            fprintf(stderr, "usage: %s [--radii 30,40] [--seeds N] [--phi 0.4] [--touching]\n", argv[0]);
            return 2;
        }
    }
    dust_material m = dust_material_ice();
    printf("%-8s %-5s %-8s %-8s %-9s %-8s %-9s %-6s %-6s %-8s\n", "R/r1", "seed", "N", "sites", "contacts", "C",
           "C_inner", "comps", "skips", "build_s");
    char *save = NULL;
    for (char *tok = strtok_r(radii, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        double sumc = 0;
        for (int seed = 1; seed <= seeds; seed++) {
            dust_aggregate_params p = {.radius_over_r1 = atof(tok), .filling_factor = phi, .spacing = spacing};
            dust_rng rng;
            dust_rng_seed(&rng, (uint64_t)seed, 0);
            dust_system sys;
            dust_aggregate_report rep;
            char err[256];
            double t0 = now();
            if (dust_cpe_build(&p, &m, &rng, &sys, &rep, err, sizeof err)) {
                fprintf(stderr, "%s\n", err);
                return 1;
            }
            double t = now() - t0;
            printf("%-8s %-5d %-8zu %-8zu %-9zu %-8.4f %-9.4f %-6zu %-6zu %-8.3f\n", tok, seed, rep.n, rep.sites,
                   rep.contacts, rep.coordination, rep.coordination_interior, rep.components, rep.removal_skips, t);
            sumc += rep.coordination;
            dust_system_free(&sys);
        }
        printf("%-8s mean C over %d seeds: %.4f\n", tok, seeds, sumc / seeds);
    }
    return 0;
}
