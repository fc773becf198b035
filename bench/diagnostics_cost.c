/*
 * diagnostics_cost.c -- what DIR/diagnostics.csv costs (docs/diagnostics.md,
 * "Cost"): one sample (dust_job_diagnostics and the flushed CSV line of
 * daemon/state/diagnostics.c, diag_sample) against one step, on the
 * collision of two CPE aggregates R_agg/r1 = R (default 30, 21 600 grains),
 * ice, full Wada model, v m/s head-on (default 10), h = 0.05, one thread.
 *
 *   bench_diagnostics_cost [--radius R] [--velocity V] [--rounds K] [--steps S]
 *
 * The job steps to first contact between the aggregates, then K rounds
 * (default 8) each time S steps (default 200) without diagnostics and then
 * one sample with them (the sample of the state just reached, written to a
 * diagnostics.csv in a temporary folder), so the samples see the contact
 * network of the collision as it grows.  At the default cadence of the
 * scene (diag_every_steps: a row every E steps) the share of the stepping
 * is  t_sample / (E t_step);  it is printed with its parts.  Cost is the
 * process's CPU time (the machines are shared); medians over the rounds.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench_util.h"
#include "diagnostics.h"
#include "dust.h"
#include "scene.h"

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv)
{
    double radius = 30, velocity = 10;
    int rounds = 8;
    long steps = 200;
    for (int i = 1; i < argc; i++) {
        if (i + 1 < argc && strcmp(argv[i], "--radius") == 0)
            radius = atof(argv[++i]);
        else if (i + 1 < argc && strcmp(argv[i], "--velocity") == 0)
            velocity = atof(argv[++i]);
        else if (i + 1 < argc && strcmp(argv[i], "--rounds") == 0)
            rounds = atoi(argv[++i]);
        else if (i + 1 < argc && strcmp(argv[i], "--steps") == 0)
            steps = atol(argv[++i]);
        else {
            fprintf(stderr, "usage: bench_diagnostics_cost [--radius R] [--velocity V] [--rounds K] [--steps S]\n");
            return 2;
        }
    }
    if (rounds < 1 || rounds > 1000 || steps < 1) {
        fprintf(stderr, "bench_diagnostics_cost: --rounds in [1, 1000], --steps >= 1\n");
        return 2;
    }
    char text[1024], err[2048];
    snprintf(text, sizeof text,
             "{ \"material\": \"ice\", \"effects\": { \"normal\": \"jkr\", \"damping\": \"none\", \"sliding\": "
             "\"wada\", \"rolling\": \"wada\", \"twisting\": \"wada\" }, \"setup\": { \"kind\": \"collision\", "
             "\"relative_velocity\": %.17g, \"seed\": 1, \"aggregate\": { \"method\": \"cpe\", \"radius_over_r1\": "
             "%.17g, \"filling_factor\": 0.4, \"spacing\": \"equilibrium\" } }, \"time_step\": 0.05 }",
             velocity, radius);
    dust_scene sc;
    proto_run_options ro;
    if (proto_scene_parse_run(text, strlen(text), &sc, &ro, err, sizeof err) != DUST_OK ||
        dust_scene_resolve(&sc, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "bench_diagnostics_cost: scene: %s\n", err);
        return 1;
    }
    dust_job *job = NULL;
    double c0 = bench_cpu_seconds();
    if (dust_job_new(&job, &sc, 1, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "bench_diagnostics_cost: %s\n", err);
        return 1;
    }
    const dust_sim *sim = dust_job_sim(job);
    double setup = bench_cpu_seconds() - c0;
    int64_t every = diag_every_steps(&ro, dust_job_scene(job), dust_sim_dt(sim));
    /* to first contact between the aggregates */
    bool finished = false;
    dust_diag d;
    for (;;) {
        if (dust_job_advance(job, 10, &finished, err, sizeof err) != DUST_OK || finished) {
            fprintf(stderr, "bench_diagnostics_cost: the approach: %s\n", finished ? "ended before contact" : err);
            return 1;
        }
        dust_job_diagnostics(job, &d);
        if (d.contacts_between > 0)
            break;
    }
    int64_t touch = dust_sim_steps(sim);
    char dir[] = "/tmp/bench_diag_XXXXXX";
    if (mkdtemp(dir) == NULL) {
        perror("mkdtemp");
        return 1;
    }
    diag_file *f = NULL;
    if (diag_open(&f, dir, -1, err, sizeof err) != 0) {
        fprintf(stderr, "bench_diagnostics_cost: %s\n", err);
        return 1;
    }
    double *ts = calloc((size_t)rounds, sizeof *ts), *tsample = calloc((size_t)rounds, sizeof *tsample);
    if (ts == NULL || tsample == NULL)
        return 1;
    for (int k = 0; k < rounds; k++) {
        double a = bench_cpu_seconds();
        if (dust_job_advance(job, steps, &finished, err, sizeof err) != DUST_OK || finished) {
            fprintf(stderr, "bench_diagnostics_cost: round %d: %s\n", k, finished ? "the run ended" : err);
            return 1;
        }
        double b = bench_cpu_seconds();
        if (diag_sample(f, job, err, sizeof err) != 0) {
            fprintf(stderr, "bench_diagnostics_cost: %s\n", err);
            return 1;
        }
        double c = bench_cpu_seconds();
        ts[k] = (b - a) / (double)steps;
        tsample[k] = c - b;
    }
    dust_job_diagnostics(job, &d);
    diag_close(&f);
    char path[64];
    snprintf(path, sizeof path, "%s/%s", dir, DIAG_FILE_NAME);
    unlink(path);
    rmdir(dir);
    double t_step = median(ts, rounds), t_sample = median(tsample, rounds);
    double share = t_sample / ((double)every * t_step);
    printf("collision R_agg/r1 = %g, v = %g m/s: N = %zu grains, %zu contacts at the end (%zu between the "
           "aggregates), 1 thread\n",
           radius, velocity, dust_sim_n(sim), d.contacts, d.contacts_between);
    printf("set-up %.1f s CPU; first contact at step %lld; %d rounds of %ld steps + 1 sample, from step %lld to %lld\n",
           setup, (long long)touch, rounds, steps, (long long)touch, (long long)dust_sim_steps(sim));
    printf("step            %.3f ms CPU (median)\n", 1e3 * t_step);
    printf("sample          %.3f ms CPU (median; = %.2f steps)\n", 1e3 * t_sample, t_sample / t_step);
    printf("default cadence a row every %lld steps (diag_every_steps)\n", (long long)every);
    printf("diagnostics cost at the default cadence: %.3f %% of the time step\n", 100.0 * share);
    free(ts);
    free(tsample);
    dust_job_destroy(&job);
    return 0;
}
