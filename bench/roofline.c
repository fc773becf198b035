/*
 * roofline.c -- the limits of this machine's cores for the roofline of
 * docs/performance.md: peak double-precision arithmetic and memory
 * bandwidth, on one thread and on all.
 *
 *   bench_roofline [--threads T] [--seconds S]
 *
 * Arithmetic: 16 independent chains of acc = acc * m + a (a multiply and an
 * add, 2 flops, as the engine computes them: -ffp-contract=off, no FMA),
 * scalar (SSE2) and in 4- and 8-wide vectors (AVX2, AVX-512: GCC vector
 * types in functions compiled for those targets, used only where the CPU has
 * them), and once with fused multiply-adds (the hardware's peak, which the
 * engine cannot use without changing its rounding).  Bandwidth: the STREAM
 * triad a = b + s c over working sets from level-1-cache size to far beyond
 * the last-level cache, counting 24 bytes per element (two loads, one
 * store; the write-allocate read of a is not counted, as in STREAM).  Each
 * figure is the best of several timed repetitions; the machine is shared, so
 * read them as lower bounds of what it can do.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define CHAINS 16

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Each kernel runs n iterations of CHAINS chains of W lanes; returns a sum so
 * that nothing is optimised away.  Flops: n * CHAINS * W * 2. */
typedef double (*flop_kernel)(long n, double m, double a);

#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("no-tree-vectorize"))) /* one lane: scalar instructions */
#endif
static double flops_scalar(long n, double m, double a)
{
    double acc[CHAINS];
    for (int c = 0; c < CHAINS; c++)
        acc[c] = 1.0 + c * 1e-3;
    for (long it = 0; it < n; it++)
        for (int c = 0; c < CHAINS; c++)
            acc[c] = acc[c] * m + a;
    double s = 0;
    for (int c = 0; c < CHAINS; c++)
        s += acc[c];
    return s;
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define HAVE_X86_VECTORS 1
typedef double v4d __attribute__((vector_size(32)));
typedef double v8d __attribute__((vector_size(64)));

__attribute__((target("avx2"))) static double flops_avx2(long n, double m, double a)
{
    v4d acc[CHAINS], vm = {m, m, m, m}, va = {a, a, a, a};
    for (int c = 0; c < CHAINS; c++)
        for (int l = 0; l < 4; l++)
            acc[c][l] = 1.0 + c * 1e-3 + l * 1e-4;
    for (long it = 0; it < n; it++)
        for (int c = 0; c < CHAINS; c++)
            acc[c] = acc[c] * vm + va;
    double s = 0;
    for (int c = 0; c < CHAINS; c++)
        for (int l = 0; l < 4; l++)
            s += acc[c][l];
    return s;
}

__attribute__((target("avx512f"))) static double flops_avx512(long n, double m, double a)
{
    v8d acc[CHAINS], vm, va;
    for (int l = 0; l < 8; l++) {
        vm[l] = m;
        va[l] = a;
    }
    for (int c = 0; c < CHAINS; c++)
        for (int l = 0; l < 8; l++)
            acc[c][l] = 1.0 + c * 1e-3 + l * 1e-4;
    for (long it = 0; it < n; it++)
        for (int c = 0; c < CHAINS; c++)
            acc[c] = acc[c] * vm + va;
    double s = 0;
    for (int c = 0; c < CHAINS; c++)
        for (int l = 0; l < 8; l++)
            s += acc[c][l];
    return s;
}

/* Fused multiply-add, written as the builtin: contraction stays off. */
__attribute__((target("avx512f,fma"))) static double flops_avx512_fma(long n, double m, double a)
{
    v8d acc[CHAINS], vm, va;
    for (int l = 0; l < 8; l++) {
        vm[l] = m;
        va[l] = a;
    }
    for (int c = 0; c < CHAINS; c++)
        for (int l = 0; l < 8; l++)
            acc[c][l] = 1.0 + c * 1e-3 + l * 1e-4;
    for (long it = 0; it < n; it++)
        for (int c = 0; c < CHAINS; c++)
            acc[c] = __builtin_ia32_vfmaddpd512_mask(acc[c], vm, va, (unsigned char)0xff, 4);
    double s = 0;
    for (int c = 0; c < CHAINS; c++)
        for (int l = 0; l < 8; l++)
            s += acc[c][l];
    return s;
}
#endif

/* ------------------------------------------------------- threads */

typedef struct job {
    int kind; /* 0 flops, 1 triad */
    flop_kernel fk;
    long n;
    double sink;
    double *a, *b, *c;
    size_t len;
    int reps;
} job;

static void *run_job(void *arg)
{
    job *j = arg;
    if (j->kind == 0) {
        j->sink = j->fk(j->n, 0.999999, 1e-7);
    } else {
        for (int r = 0; r < j->reps; r++) {
            double *restrict a = j->a;
            const double *restrict b = j->b, *restrict c = j->c;
            for (size_t i = 0; i < j->len; i++)
                a[i] = b[i] + 0.5 * c[i];
            j->sink += a[r % j->len];
        }
    }
    return NULL;
}

/* Runs `threads` copies of the job at once; the wall time of the slowest. */
static double run_parallel(job *jobs, int threads)
{
    pthread_t tid[256];
    double t0 = now();
    for (int k = 1; k < threads; k++)
        pthread_create(&tid[k], NULL, run_job, &jobs[k]);
    run_job(&jobs[0]);
    for (int k = 1; k < threads; k++)
        pthread_join(tid[k], NULL);
    return now() - t0;
}

static double best_flops(flop_kernel fk, int lanes, int threads, double seconds)
{
    job jobs[256];
    long n = 1000;
    /* calibrate to about seconds/5 per repetition */
    for (;;) {
        memset(jobs, 0, sizeof jobs);
        for (int k = 0; k < threads; k++) {
            jobs[k].kind = 0;
            jobs[k].fk = fk;
            jobs[k].n = n;
        }
        double t = run_parallel(jobs, threads);
        if (t > seconds / 5 || n > (1L << 40))
            break;
        n *= 2;
    }
    double best = 0;
    for (int r = 0; r < 5; r++) {
        double t = run_parallel(jobs, threads);
        double f = (double)n * CHAINS * lanes * 2.0 * threads / t;
        if (f > best)
            best = f;
    }
    return best;
}

static double best_triad(size_t bytes_per_thread, int threads, double seconds)
{
    job jobs[256];
    memset(jobs, 0, sizeof jobs);
    size_t len = bytes_per_thread / (3 * sizeof(double));
    if (len < 64)
        len = 64;
    for (int k = 0; k < threads; k++) {
        jobs[k].kind = 1;
        jobs[k].len = len;
        jobs[k].a = malloc(len * sizeof(double));
        jobs[k].b = malloc(len * sizeof(double));
        jobs[k].c = malloc(len * sizeof(double));
        if (!jobs[k].a || !jobs[k].b || !jobs[k].c) {
            fprintf(stderr, "out of memory\n");
            exit(1);
        }
        for (size_t i = 0; i < len; i++) {
            jobs[k].a[i] = 0;
            jobs[k].b[i] = 1.0;
            jobs[k].c[i] = 2.0;
        }
        jobs[k].reps = 1;
    }
    int reps = 1;
    for (;;) {
        for (int k = 0; k < threads; k++)
            jobs[k].reps = reps;
        double t = run_parallel(jobs, threads);
        if (t > seconds / 5 || reps > (1 << 28))
            break;
        reps *= 2;
    }
    double best = 0;
    for (int r = 0; r < 5; r++) {
        double t = run_parallel(jobs, threads);
        double bw = 24.0 * (double)len * reps * threads / t;
        if (bw > best)
            best = bw;
    }
    for (int k = 0; k < threads; k++) {
        free(jobs[k].a);
        free(jobs[k].b);
        free(jobs[k].c);
    }
    return best;
}

typedef struct kernel_row {
    const char *name;
    flop_kernel fk;
    int lanes, ok;
} kernel_row;

int main(int argc, char **argv)
{
    int all = (int)sysconf(_SC_NPROCESSORS_ONLN);
    double seconds = 1.0;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--threads") && a + 1 < argc)
            all = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--seconds") && a + 1 < argc)
            seconds = atof(argv[++a]);
        else {
            fprintf(stderr, "usage: %s [--threads T] [--seconds S]\n", argv[0]);
            return 2;
        }
    }
    if (all < 1 || all > 256)
        all = 1;
    int tlist[2] = {1, all}, nt = all > 1 ? 2 : 1;
    printf("double-precision arithmetic, GFLOP/s (multiply + add = 2 flops; best of 5)\n");
    printf("%-28s", "kernel");
    for (int t = 0; t < nt; t++)
        printf(" %8d thr", tlist[t]);
    printf("\n");
    kernel_row ks[4] = {{"scalar mul+add", flops_scalar, 1, 1}};
    int nk = 1;
#if defined(HAVE_X86_VECTORS)
    ks[nk++] = (kernel_row){"4-wide mul+add (AVX2)", flops_avx2, 4, __builtin_cpu_supports("avx2")};
    ks[nk++] = (kernel_row){"8-wide mul+add (AVX-512)", flops_avx512, 8, __builtin_cpu_supports("avx512f")};
    ks[nk++] = (kernel_row){"8-wide FMA (AVX-512, peak)", flops_avx512_fma, 8,
                            __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma")};
#endif
    for (int k = 0; k < nk; k++) {
        printf("%-28s", ks[k].name);
        for (int t = 0; t < nt; t++) {
            if (ks[k].ok)
                printf(" %12.1f", 1e-9 * best_flops(ks[k].fk, ks[k].lanes, tlist[t], seconds));
            else
                printf(" %12s", "n/a");
        }
        printf("\n");
    }
    printf("\nSTREAM triad a = b + s c, GB/s (24 bytes per element; best of 5)\n");
    printf("%-28s", "working set per thread");
    for (int t = 0; t < nt; t++)
        printf(" %8d thr", tlist[t]);
    printf("\n");
    const size_t sizes[] = {24u << 10, 384u << 10, 6u << 20, 24u << 20, 384u << 20};
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        char label[32];
        if (sizes[s] >= (1u << 20))
            snprintf(label, sizeof label, "%zu MiB", sizes[s] >> 20);
        else
            snprintf(label, sizeof label, "%zu KiB", sizes[s] >> 10);
        printf("%-28s", label);
        for (int t = 0; t < nt; t++)
            printf(" %12.1f", 1e-9 * best_triad(sizes[s], tlist[t], seconds));
        printf("\n");
    }
    return 0;
}
