/*
 * gpu.c -- throughput of the device engine against the CPU engine on the
 * collision scenes of the study: R_agg/r1 = 30, 50, 70 (21 600, 100 000,
 * 274 400 particles), v = 10 m/s, h = 0.05, full model, no damping
 * (docs/gpu.md, docs/performance.md).
 *
 *   bench_gpu [--radius 30,50,70] [--steps N] [--approach N] [--threads T]
 *             [--engine cuda|gpu-host] [--velocity V]
 *
 * For each radius: the scene is set up on the CPU (dust_job_new), the
 * device engine runs the approach (--approach steps, default 500: the
 * aggregates touch after about 370), and from that state both engines take
 * --steps steps: the CPU engine with T threads (default: every online
 * CPU) and the device engine.  Prints particle-steps/s and contact
 * updates/s of each, their ratio, the largest position difference between
 * the two after the same steps (in r1; they agree to round-off at first,
 * then as chaos allows), and the effective memory traffic of the device's
 * contact pass under the byte model of docs/gpu.md.  Figures only; nothing
 * is asserted.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, sysconf */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "dust.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Bytes moved per contact update and per free slot in the device's contact
 * pass and gather (docs/gpu.md, "byte model"). */
#define BYTES_PER_CONTACT 640.0
#define BYTES_PER_FREE_SLOT 180.0

static int step(dust_sim *s, long n)
{
    char err[512] = "";
    dust_status st = dust_sim_step(s, n, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "bench_gpu: step failed (%s engine): %s: %s\n", dust_engine_name(dust_sim_engine(s)),
                dust_strerror(st), err);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    char radii[64] = "30,50,70";
    long steps = 300, approach = 500;
    int threads = (int)sysconf(_SC_NPROCESSORS_ONLN);
    double v = 10.0;
    dust_engine engine = DUST_ENGINE_CUDA;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--radius") && a + 1 < argc)
            snprintf(radii, sizeof radii, "%s", argv[++a]);
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc)
            steps = atol(argv[++a]);
        else if (!strcmp(argv[a], "--approach") && a + 1 < argc)
            approach = atol(argv[++a]);
        else if (!strcmp(argv[a], "--threads") && a + 1 < argc)
            threads = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--velocity") && a + 1 < argc)
            v = atof(argv[++a]);
        else if (!strcmp(argv[a], "--engine") && a + 1 < argc && dust_engine_parse(argv[a + 1]) > 0)
            engine = (dust_engine)dust_engine_parse(argv[++a]);
        else {
            fprintf(stderr, "usage: %s [--radius 30,50,70] [--steps N] [--approach N] [--threads T] "
                            "[--engine cuda|gpu-host] [--velocity V]\n", argv[0]);
            return 2;
        }
    }
    char why[256] = "";
    if (!dust_engine_available(engine, why, sizeof why)) {
        printf("bench_gpu: the %s engine cannot run here: %s\n", dust_engine_name(engine), why);
        return 77;
    }
    printf("device: %s\nCPU engine: %d threads (%d online CPUs)\n", dust_engine_device(engine), threads,
           (int)sysconf(_SC_NPROCESSORS_ONLN));
    double peak_bw, peak_fp;
    if (dust_engine_peaks(engine, &peak_bw, &peak_fp) == 0)
        printf("device peaks (measured): memory %.0f GB/s (copy, read + write), FP64 %.1f Tflop/s (FMA chains)\n",
               peak_bw * 1e-9, peak_fp * 1e-12);
    printf("scene: collision, v = %g m/s, h = 0.05, full model, no damping; %ld approach steps on the device, "
           "then %ld timed steps on each engine\n\n", v, approach, steps);
    printf("%6s %9s %9s %14s %14s %8s %12s %12s\n", "R/r1", "N", "contacts", "cpu p-steps/s", "gpu p-steps/s",
           "ratio", "max|dx|/r1", "gpu GB/s");
    char list[64];
    snprintf(list, sizeof list, "%s", radii);
    for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
        double radius = atof(tok);
        dust_scene sc = dust_scene_default();
        sc.kind = DUST_SETUP_COLLISION;
        sc.collision.relative_velocity = v;
        sc.collision.seed = 1;
        sc.collision.aggregate.radius_over_r1 = radius;
        sc.collision.aggregate.filling_factor = 0.4;
        sc.time_step = 0.05;
        char err[512] = "";
        double t0 = now();
        dust_job *job = NULL;
        if (dust_job_new(&job, &sc, threads, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "bench_gpu: set-up failed: %s\n", err);
            return 1;
        }
        double t_setup = now() - t0;
        dust_state s0;
        dust_sim *gpu = NULL, *cpu = NULL;
        if (dust_sim_export(dust_job_sim(job), &s0) != DUST_OK ||
            dust_sim_import(&gpu, &s0, threads, err, sizeof err) != DUST_OK ||
            dust_sim_set_engine(gpu, engine, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "bench_gpu: cannot start the %s engine: %s\n", dust_engine_name(engine), err);
            return 1;
        }
        dust_state_free(&s0);
        dust_job_destroy(&job);
        if (step(gpu, approach))
            return 1;
        dust_state s1;
        if (dust_sim_export(gpu, &s1) != DUST_OK || dust_sim_import(&cpu, &s1, threads, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "bench_gpu: cannot hand the state to the CPU engine: %s\n", err);
            return 1;
        }
        dust_state_free(&s1);
        dust_sim_set_fixed_threads(cpu, 1); /* all T threads every step: no solo throttle */
        size_t n = dust_sim_n(gpu);
        dust_counters c0;
        dust_sim_counters(cpu, &c0);

        double tc = now();
        if (step(cpu, steps))
            return 1;
        tc = now() - tc;
        double tg = now();
        if (step(gpu, steps)) /* returns after the device finished (one small read-back) */
            return 1;
        tg = now() - tg;

        const double *xc = dust_sim_positions(cpu), *xg = dust_sim_positions(gpu);
        double dmax = 0.0;
        for (size_t k = 0; k < 3 * n; k++)
            dmax = fmax(dmax, fabs(xc[k] - xg[k]));
        dmax /= dust_sim_radius(cpu, 0);
        dust_counters cc;
        dust_sim_counters(gpu, &cc);
        double contacts = 0.5 * (double)(c0.contacts + cc.contacts);
        double ps_cpu = (double)n * (double)steps / tc, ps_gpu = (double)n * (double)steps / tg;
        /* free slots are not counted by the engine; about 1.4 per contact in these aggregates (docs/gpu.md) */
        double bytes = (double)steps * (contacts * BYTES_PER_CONTACT + 1.4 * contacts * BYTES_PER_FREE_SLOT);
        printf("%6g %9zu %9.0f %14.4g %14.4g %8.2f %12.3g %12.1f\n", radius, n, contacts, ps_cpu, ps_gpu,
               ps_gpu / ps_cpu, dmax, bytes / tg * 1e-9);
        printf("       (set-up %.1f s on the CPU; contact updates/s: cpu %.4g, gpu %.4g)\n", t_setup,
               contacts * (double)steps / tc, contacts * (double)steps / tg);
        fflush(stdout);
        dust_sim_destroy(&cpu);
        dust_sim_destroy(&gpu);
    }
    return 0;
}
