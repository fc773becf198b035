/*
 * throughput.c -- engine throughput on the collision scene of the target
 * study's smallest size: R_agg/r1 = 30 (2 x 10800 particles), v = 10 m/s,
 * dt = 0.05 t_c, full model (JKR, sliding, rolling, twisting), no damping.
 *
 *   bench_throughput [--radius R] [--velocity V] [--steps N] [--threads 1,2]
 *                    [--effects full|normal] [--skip S] [--reps K] [--fixed-threads]
 *                    [--sort none|morton|cell|random]
 *   bench_throughput [--radius R] [--velocity V] --write-lammps FILE
 *
 * Prints particle-steps per second and contact updates per second (existing
 * contacts x steps) for each thread count, and checks that every run ends in
 * bitwise the same state.  --skip S first advances the collision S steps
 * (not timed) so that the timed steps are late in the collision, with the
 * particles moved from their lattice order; every timed run then starts from
 * that same state (dust_sim_export / dust_sim_import).  --reps K repeats the
 * list of thread counts K times, interleaved (1 2 1 2 ...), as comparisons on
 * a shared machine must be; the closing lines give the median and the range
 * for each thread count, and the median per CPU second of the process (all
 * its threads: CLOCK_PROCESS_CPUTIME_ID), which time-slicing with other work
 * inflates less than wall time.  --fixed-threads keeps every step on the given
 * threads (dust_sim_set_fixed_threads); by default the engine may run
 * steps on one thread when that is faster on a busy machine, and each line
 * says how many ("solo").  Each line carries the load average (from
 * /proc/loadavg) before the run.
 *
 * --sort morton renumbers the grains of each aggregate (target, projectile)
 * in the Morton (Z) order of cells of edge 2 r (ties by the old index)
 * before the engine sees them: a measure of what particle locality gains
 * (docs/performance.md "Particle locality").  It is a different scene
 * numbering, so its state hash differs from the unsorted one's; the engine
 * keeps the order it is given.  --sort random renumbers them in a fixed
 * pseudo-random order: the worst case, to show what locality is worth;
 * --sort cell in row-major order of those cells (x, then y, then z), the
 * order of the neighbour build's cell keys (engine/nlist.c).
 *
 * --write-lammps FILE writes the scene's initial state as a LAMMPS data file
 * (atom_style sphere, SI) and FILE.vars with the time step, skin and
 * material constants, for bench/lammps/collision.in (bench/vs_lammps.sh).
 *
 * The steps are taken from the start of the approach; with the default gap
 * of 0.5 r1 the aggregates touch after about 370 steps, so use --steps 2000
 * or more to include the impact.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, strtok_r */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dust.h"

#define MAX_RUNS 256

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

/* CPU time of the process (all its threads), s. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The 1-minute load average, or -1. */
static double load1(void)
{
    FILE *f = fopen("/proc/loadavg", "r");
    double l = -1.0;
    if (f) {
        if (fscanf(f, "%lf", &l) != 1)
            l = -1.0;
        fclose(f);
    }
    return l;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* LAMMPS data file of the initial state, and its variables. */
static int write_lammps(const char *path, const dust_system *sys, const dust_scene *sc)
{
    const dust_material *m = &sys->materials[0];
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < sys->n; i++)
        for (int c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], sys->x[3 * i + c]);
            hi[c] = fmax(hi[c], sys->x[3 * i + c]);
        }
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "LAMMPS data file written by dustdem bench_throughput (R_agg/r1 = %g, v = %g m/s, seed %llu)\n\n",
            sc->collision.aggregate.radius_over_r1, sc->collision.relative_velocity,
            (unsigned long long)sc->collision.seed);
    fprintf(f, "%zu atoms\n1 atom types\n\n", sys->n);
    const double pad = 20.0 * m->radius; /* the box is shrink-wrapped (boundary m) anyway */
    fprintf(f, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\n", lo[0] - pad, hi[0] + pad,
            lo[1] - pad, hi[1] + pad, lo[2] - pad, hi[2] + pad);
    fprintf(f, "Atoms # sphere\n\n");
    for (size_t i = 0; i < sys->n; i++)
        fprintf(f, "%zu 1 %.17g %.17g %.17g %.17g %.17g\n", i + 1, 2.0 * m->radius, m->density, sys->x[3 * i],
                sys->x[3 * i + 1], sys->x[3 * i + 2]);
    fprintf(f, "\nVelocities\n\n");
    for (size_t i = 0; i < sys->n; i++)
        fprintf(f, "%zu %.17g %.17g %.17g %.17g %.17g %.17g\n", i + 1, sys->v[3 * i], sys->v[3 * i + 1],
                sys->v[3 * i + 2], sys->w[3 * i], sys->w[3 * i + 1], sys->w[3 * i + 2]);
    if (fclose(f))
        return -1;

    char vpath[1024];
    snprintf(vpath, sizeof vpath, "%s.vars", path);
    f = fopen(vpath, "w");
    if (!f)
        return -1;
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    double tc = dust_time_unit(m);
    fprintf(f, "# written by dustdem bench_throughput: constants of the scene in %s (SI)\n", path);
    fprintf(f, "variable dt equal %.17g       # h t_c, h = %g, t_c = %.6g s\n", sc->time_step * tc, sc->time_step,
            tc);
    fprintf(f, "variable skin equal %.17g     # 0.3 r1, dustdem's default\n", 0.3 * m->radius);
    fprintf(f, "variable E equal %.17g\nvariable nu equal %.17g\nvariable gamma equal %.17g\n", m->youngs_modulus,
            m->poisson_ratio, m->surface_energy);
    fprintf(f, "variable kr equal %.17g       # rolling stiffness 4 F_c / R (Wada)\n", pc.kr);
    fprintf(f, "variable natoms equal %zu\n", sys->n);
    return fclose(f) ? -1 : 0;
}

/* Spreads the low 21 bits of v to every third bit. */
static uint64_t spread3(uint64_t v)
{
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
}

typedef struct sort_key {
    uint64_t key;
    int32_t idx;
} sort_key;

static int cmp_sort_key(const void *a, const void *b)
{
    const sort_key *x = a, *y = b;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return (x->idx > y->idx) - (x->idx < y->idx);
}

/* --sort morton: renumbers the particles of [0, n_target) and of [n_target, n)
 * each in Morton order of cells of edge 2 r_max (rowmajor: in row-major
 * order of those cells); contacts follow.  --sort
 * random (random != 0): a fixed pseudo-random order instead, the worst case
 * of locality. */
static int sort_particles(dust_system *sys, int random, int rowmajor)
{
    size_t n = sys->n;
    double rmax = 0.0;
    for (int m = 0; m < sys->n_materials; m++)
        if (sys->materials[m].radius > rmax)
            rmax = sys->materials[m].radius;
    double inv = 1.0 / (2.0 * rmax);
    sort_key *k = malloc((n + 1) * sizeof *k);
    int32_t *newid = malloc((n + 1) * sizeof *newid);
    double *tmp = malloc((3 * n + 1) * sizeof *tmp);
    uint8_t *mt = malloc(n + 1);
    if (!k || !newid || !tmp || !mt) {
        free(k);
        free(newid);
        free(tmp);
        free(mt);
        return -1;
    }
    size_t bounds[3] = {0, sys->n_target ? sys->n_target : n, n};
    for (int part = 0; part < 2; part++) {
        size_t a = bounds[part], b = bounds[part + 1];
        for (size_t i = a; i < b; i++) {
            uint64_t c[3];
            for (int d = 0; d < 3; d++)
                c[d] = (uint64_t)((int64_t)floor(sys->x[3 * i + d] * inv) + (1 << 20));
            k[i].key = spread3(c[0]) << 2 | spread3(c[1]) << 1 | spread3(c[2]);
            if (rowmajor) /* the neighbour build's cell order: x, then y, then z */
                k[i].key = c[0] << 42 | c[1] << 21 | c[2];
            if (random) { /* splitmix64 of the index */
                uint64_t z = (uint64_t)i + 0x9E3779B97F4A7C15ull;
                z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
                z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
                k[i].key = z ^ (z >> 31);
            }
            k[i].idx = (int32_t)i;
        }
        if (b > a)
            qsort(&k[a], b - a, sizeof *k, cmp_sort_key);
    }
    for (size_t q = 0; q < n; q++)
        newid[k[q].idx] = (int32_t)q;
    double *arr[3] = {sys->x, sys->v, sys->w};
    for (int a = 0; a < 3; a++) {
        for (size_t q = 0; q < n; q++)
            memcpy(&tmp[3 * q], &arr[a][3 * (size_t)k[q].idx], 3 * sizeof *tmp);
        memcpy(arr[a], tmp, 3 * n * sizeof *tmp);
    }
    for (size_t q = 0; q < n; q++)
        mt[q] = sys->material[k[q].idx];
    memcpy(sys->material, mt, n);
    for (size_t c = 0; c < sys->n_contacts; c++) {
        int32_t i = newid[sys->contacts[2 * c]], j = newid[sys->contacts[2 * c + 1]];
        sys->contacts[2 * c] = i < j ? i : j;
        sys->contacts[2 * c + 1] = i < j ? j : i;
    }
    free(k);
    free(newid);
    free(tmp);
    free(mt);
    return 0;
}

int main(int argc, char **argv)
{
    double radius = 30, v = 10, h = 0.05;
    long steps = 1000, skip = 0;
    int reps = 1, fixed = 0;
    char threads_list[64] = "1,2";
    const char *effects = "full", *lammps = NULL, *sort = "none";
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--radius") && a + 1 < argc)
            radius = atof(argv[++a]);
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc)
            steps = atol(argv[++a]);
        else if (!strcmp(argv[a], "--skip") && a + 1 < argc)
            skip = atol(argv[++a]);
        else if (!strcmp(argv[a], "--reps") && a + 1 < argc)
            reps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--threads") && a + 1 < argc)
            snprintf(threads_list, sizeof threads_list, "%s", argv[++a]);
        else if (!strcmp(argv[a], "--effects") && a + 1 < argc)
            effects = argv[++a];
        else if (!strcmp(argv[a], "--velocity") && a + 1 < argc)
            v = atof(argv[++a]);
        else if (!strcmp(argv[a], "--fixed-threads"))
            fixed = 1;
        else if (!strcmp(argv[a], "--sort") && a + 1 < argc)
            sort = argv[++a];
        else if (!strcmp(argv[a], "--write-lammps") && a + 1 < argc)
            lammps = argv[++a];
        else {
            fprintf(stderr, "usage: %s [--radius R] [--velocity V] [--steps N] [--threads 1,2] "
                            "[--effects full|normal] [--skip S] [--reps K] [--fixed-threads] [--sort none|morton|cell|random] [--write-lammps FILE]\n", argv[0]);
            return 2;
        }
    }
    if (steps < 1 || skip < 0 || reps < 1 || (strcmp(effects, "full") && strcmp(effects, "normal"))) {
        fprintf(stderr, "bad --steps, --skip, --reps or --effects\n");
        return 2;
    }
    int thr[32], nthr = 0;
    char *save = NULL;
    for (char *tok = strtok_r(threads_list, ",", &save); tok && nthr < 32; tok = strtok_r(NULL, ",", &save))
        if ((thr[nthr] = atoi(tok)) > 0)
            nthr++;
    if (nthr == 0 || (long)nthr * reps > MAX_RUNS) {
        fprintf(stderr, "bad --threads or too many runs\n");
        return 2;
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
    dust_aggregate_report ra, rb;
    double t0 = now();
    if (dust_collision_build(&sc, &sys, &ra, &rb, err, sizeof err)) {
        fprintf(stderr, "build: %s\n", err);
        return 1;
    }
    if (!strcmp(sort, "morton") || !strcmp(sort, "random") || !strcmp(sort, "cell")) {
        if (sort_particles(&sys, !strcmp(sort, "random"), !strcmp(sort, "cell"))) {
            fprintf(stderr, "sort: out of memory\n");
            return 1;
        }
    } else if (strcmp(sort, "none")) {
        fprintf(stderr, "bad --sort %s (none, morton, cell or random)\n", sort);
        return 2;
    }
    printf("particle order: %s\n", sort);
    printf("scene: R_agg/r1 = %g, v = %g m/s, h = %g, effects %s: %zu particles, %zu initial contacts "
           "(built in %.2f s)\n",
           radius, v, h, effects, sys.n, sys.n_contacts, now() - t0);
    if (lammps) {
        if (write_lammps(lammps, &sys, &sc)) {
            fprintf(stderr, "cannot write %s\n", lammps);
            return 1;
        }
        printf("wrote %s and %s.vars\n", lammps, lammps);
        dust_system_free(&sys);
        return 0;
    }

    /* the start state of every timed run */
    dust_sim_params p0 = {.effects = sc.effects, .time_step = sc.time_step, .threads = thr[nthr - 1], .skin = 0};
    dust_sim *s0;
    if (dust_sim_new(&s0, &sys, &p0, err, sizeof err)) {
        fprintf(stderr, "sim: %s\n", err);
        return 1;
    }
    if (skip > 0) {
        double w0 = now();
        if (dust_sim_step(s0, skip, err, sizeof err)) {
            fprintf(stderr, "step: %s\n", err);
            return 1;
        }
        printf("skipped %ld steps (not timed, %.1f s): the timed steps start at step %lld\n", skip, now() - w0,
               (long long)dust_sim_steps(s0));
    }
    dust_state start;
    if (dust_sim_export(s0, &start)) {
        fprintf(stderr, "export failed\n");
        return 1;
    }
    printf("simd level: %s\n", dust_sim_simd(s0));
    dust_sim_destroy(&s0);

    printf("%-8s %-8s %-10s %-12s %-16s %-16s %-10s %-6s %-6s %s\n", "threads", "rep", "steps", "wall_s",
           "particle_steps/s", "contact_upd/s", "ns/contact", "load1", "solo", "per_cpu_s");
    uint64_t ref_hash = 0;
    int all_equal = 1;
    double rate[MAX_RUNS], rate_cpu[MAX_RUNS];
    int rate_thr[MAX_RUNS], nrun = 0;
    dust_counters c_end;
    memset(&c_end, 0, sizeof c_end);
    for (int rep = 0; rep < reps; rep++)
        for (int t = 0; t < nthr; t++) {
            dust_sim *s;
            if (dust_sim_import(&s, &start, thr[t], err, sizeof err)) {
                fprintf(stderr, "import: %s\n", err);
                return 1;
            }
            dust_sim_set_fixed_threads(s, fixed);
            double load = load1();
            double contact_steps = 0;
            long chunk = 50, done = 0;
            double w0 = now(), c0s = cpu_now();
            while (done < steps) {
                long k = steps - done < chunk ? steps - done : chunk;
                dust_counters c0, c1;
                dust_sim_counters(s, &c0);
                if (dust_sim_step(s, k, err, sizeof err)) {
                    fprintf(stderr, "step: %s\n", err);
                    return 1;
                }
                dust_sim_counters(s, &c1);
                contact_steps += 0.5 * (double)(c0.contacts + c1.contacts) * (double)k;
                done += k;
            }
            double wall = now() - w0, cpu = cpu_now() - c0s;
            double r = (double)sys.n * (double)steps / wall, rc = (double)sys.n * (double)steps / cpu;
            printf("%-8d %-8d %-10ld %-12.3f %-16.4g %-16.4g %-10.1f %-6.2f %-6lld %.4g\n", thr[t], rep + 1, steps, wall,
                   r, contact_steps / wall, 1e9 * wall / contact_steps, load, (long long)dust_sim_solo_steps(s), rc);
            fflush(stdout);
            rate[nrun] = r;
            rate_cpu[nrun] = rc;
            rate_thr[nrun++] = thr[t];
            uint64_t hs = state_hash(s);
            if (rep == 0 && t == 0)
                ref_hash = hs;
            else if (hs != ref_hash)
                all_equal = 0;
            dust_sim_counters(s, &c_end);
            dust_sim_destroy(&s);
        }
    printf("state hash %016" PRIx64 "; every run bitwise equal to the first: %s\n", ref_hash, all_equal ? "yes" : "NO");
    printf("at the end: contacts %lld, created %lld, deleted %lld, neighbour builds %lld\n", (long long)c_end.contacts,
           (long long)c_end.created, (long long)c_end.deleted, (long long)c_end.nlist_builds);
    for (int t = 0; t < nthr; t++) {
        double v_[MAX_RUNS], vc[MAX_RUNS];
        int k = 0;
        for (int r = 0; r < nrun; r++)
            if (rate_thr[r] == thr[t]) {
                vc[k] = rate_cpu[r];
                v_[k++] = rate[r];
            }
        qsort(v_, (size_t)k, sizeof *v_, cmp_double);
        qsort(vc, (size_t)k, sizeof *vc, cmp_double);
        double med = k % 2 ? v_[k / 2] : 0.5 * (v_[k / 2 - 1] + v_[k / 2]);
        double medc = k % 2 ? vc[k / 2] : 0.5 * (vc[k / 2 - 1] + vc[k / 2]);
        printf("summary threads %d: median %.4g particle-steps/s (%.4g per thread), range %.4g .. %.4g, %d runs; "
               "per CPU second %.4g\n",
               thr[t], med, med / thr[t], v_[0], v_[k - 1], k, medc);
    }
    dust_state_free(&start);
    dust_system_free(&sys);
    return all_equal ? 0 : 3;
}
