/*
 * pool.c -- the team of threads of a simulation (pool.h).
 *
 * Protocol of one pool_for (job number t):
 *   caller  claim = (t, BUSY); release fence; job fields; done = 0;
 *           claim = (t, 0) (release); seq = t; wake sleeping workers;
 *           claims chunks itself; waits until done == nchunks.
 *   worker  waits until seq changes, then claims chunks: reads claim
 *           (acquire), reads the job fields, acquire fence, and takes chunk
 *           idx by a compare-and-swap of (t, idx) -> (t, idx + 1).  A worker
 *           that wakes late still holds an old t: its swap fails because
 *           the tag moved on, so it can never run a chunk of a job with the
 *           fields of another (the fences make a field read that saw a
 *           newer job's value imply that the swap sees the newer tag).
 * Each finished chunk increments done; the one that completes the job wakes
 * the caller if it sleeps.  Sleep/wake pairs (seq with sleeping_workers,
 * done with caller_sleeping) are sequentially consistent on both sides, so
 * a wake-up cannot be lost: either the waker sees the sleeper's flag or the
 * sleeper's futex sees the new value.
 */
#define _GNU_SOURCE /* syscall() */
#include "engine/pool.h"

#include <limits.h>
#include <pthread.h>
#include <stdalign.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#if defined(__linux__)
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>
#else
#include <sched.h>
#endif

/* How long a waiting thread spins before it sleeps, ns.  A futex sleep and
 * wake-up costs some 5-50 us here; spinning longer than that only pays when
 * the machine is idle, and costs the thread it waits for its core when not. */
#define POOL_SPIN_NS 50000u

#define CLAIM_BUSY 0xffffffffu

struct sim_pool {
    int threads;
    int started; /* workers running */
    pthread_t *tid;
    /* written by the caller per job, read by workers (see the protocol) */
    alignas(64) _Atomic(pool_chunk_fn) fn;
    _Atomic(void *) ctx;
    _Atomic uint32_t nchunks;
    _Atomic uint32_t seq; /* futex word of the workers: number of the newest job */
    _Atomic int sleeping_workers;
    _Atomic int quit;
    alignas(64) _Atomic uint64_t claim; /* (job << 32) | next chunk */
    alignas(64) _Atomic uint32_t done;  /* futex word of the caller: chunks finished */
    _Atomic int caller_sleeping;
    uint32_t last; /* caller only: number of the last job */
};

static void futex_wait(_Atomic uint32_t *w, uint32_t val)
{
#if defined(__linux__)
    syscall(SYS_futex, (uint32_t *)w, FUTEX_WAIT_PRIVATE, val, NULL, NULL, 0);
#else
    (void)w;
    (void)val;
    sched_yield();
#endif
}

static void futex_wake_all(_Atomic uint32_t *w)
{
#if defined(__linux__)
    syscall(SYS_futex, (uint32_t *)w, FUTEX_WAKE_PRIVATE, INT_MAX, NULL, NULL, 0);
#else
    (void)w;
#endif
}

static inline void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

static uint64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* Spins, at most POOL_SPIN_NS, until (*w == val) == want; 1 if it got there. */
static int spin_for(_Atomic uint32_t *w, uint32_t val, int want)
{
    uint64_t t0 = 0;
    for (unsigned it = 1;; it++) {
        if ((atomic_load_explicit(w, memory_order_acquire) == val) == want)
            return 1;
        cpu_relax();
        if ((it & 63u) == 0) {
            uint64_t t = now_ns();
            if (!t0)
                t0 = t;
            else if (t - t0 > POOL_SPIN_NS)
                return 0;
        }
    }
}

/* Claims and runs chunks of job `tag` until none is left. */
static void run_chunks(sim_pool *p, uint32_t tag)
{
    for (;;) {
        uint64_t w = atomic_load_explicit(&p->claim, memory_order_acquire);
        if ((uint32_t)(w >> 32) != tag)
            return;
        uint32_t idx = (uint32_t)w;
        uint32_t n = atomic_load_explicit(&p->nchunks, memory_order_relaxed);
        pool_chunk_fn fn = atomic_load_explicit(&p->fn, memory_order_relaxed);
        void *ctx = atomic_load_explicit(&p->ctx, memory_order_relaxed);
        atomic_thread_fence(memory_order_acquire);
        if (idx == CLAIM_BUSY || idx >= n)
            return;
        if (!atomic_compare_exchange_weak_explicit(&p->claim, &w, w + 1, memory_order_acq_rel,
                                                   memory_order_relaxed))
            continue;
        fn(ctx, idx);
        uint32_t d = atomic_fetch_add_explicit(&p->done, 1, memory_order_seq_cst) + 1;
        if (d == n && atomic_load_explicit(&p->caller_sleeping, memory_order_seq_cst))
            futex_wake_all(&p->done);
    }
}

static void *worker_main(void *arg)
{
    sim_pool *p = arg;
    uint32_t seen = 0;
    for (;;) {
        if (!spin_for(&p->seq, seen, 0)) {
            atomic_fetch_add_explicit(&p->sleeping_workers, 1, memory_order_seq_cst);
            while (atomic_load_explicit(&p->seq, memory_order_seq_cst) == seen)
                futex_wait(&p->seq, seen);
            atomic_fetch_sub_explicit(&p->sleeping_workers, 1, memory_order_seq_cst);
        }
        seen = atomic_load_explicit(&p->seq, memory_order_acquire);
        if (atomic_load_explicit(&p->quit, memory_order_acquire))
            return NULL;
        run_chunks(p, seen);
    }
}

static void publish(sim_pool *p, uint32_t t)
{
    atomic_store_explicit(&p->seq, t, memory_order_seq_cst);
    if (atomic_load_explicit(&p->sleeping_workers, memory_order_seq_cst) > 0)
        futex_wake_all(&p->seq);
}

int pool_new(sim_pool **out, int threads)
{
    *out = NULL;
    if (threads < 2)
        return -1;
    sim_pool *p = aligned_alloc(64, (sizeof *p + 63) / 64 * 64);
    if (!p)
        return -1;
    memset(p, 0, sizeof *p);
    p->threads = threads;
    atomic_init(&p->fn, NULL);
    atomic_init(&p->ctx, NULL);
    atomic_init(&p->nchunks, 0);
    atomic_init(&p->seq, 0);
    atomic_init(&p->sleeping_workers, 0);
    atomic_init(&p->quit, 0);
    atomic_init(&p->claim, 0);
    atomic_init(&p->done, 0);
    atomic_init(&p->caller_sleeping, 0);
    p->tid = malloc((size_t)(threads - 1) * sizeof *p->tid);
    if (!p->tid) {
        free(p);
        return -1;
    }
    for (int k = 0; k < threads - 1; k++) {
        if (pthread_create(&p->tid[k], NULL, worker_main, p) != 0) {
            pool_destroy(&p);
            return -1;
        }
        p->started++;
    }
    *out = p;
    return 0;
}

void pool_destroy(sim_pool **pp)
{
    if (!pp || !*pp)
        return;
    sim_pool *p = *pp;
    atomic_store_explicit(&p->quit, 1, memory_order_seq_cst);
    publish(p, p->last + 1);
    for (int k = 0; k < p->started; k++)
        pthread_join(p->tid[k], NULL);
    free(p->tid);
    free(p);
    *pp = NULL;
}

int pool_threads(const sim_pool *p) { return p ? p->threads : 1; }

void pool_for(sim_pool *p, size_t nchunks, pool_chunk_fn fn, void *ctx)
{
    if (!p || nchunks <= 1 || nchunks >= CLAIM_BUSY) {
        for (size_t c = 0; c < nchunks; c++)
            fn(ctx, c);
        return;
    }
    uint32_t n = (uint32_t)nchunks, t = ++p->last;
    atomic_store_explicit(&p->claim, ((uint64_t)t << 32) | CLAIM_BUSY, memory_order_seq_cst);
    atomic_thread_fence(memory_order_release);
    atomic_store_explicit(&p->fn, fn, memory_order_relaxed);
    atomic_store_explicit(&p->ctx, ctx, memory_order_relaxed);
    atomic_store_explicit(&p->nchunks, n, memory_order_relaxed);
    atomic_store_explicit(&p->done, 0, memory_order_relaxed);
    atomic_store_explicit(&p->claim, (uint64_t)t << 32, memory_order_release);
    publish(p, t);
    run_chunks(p, t);
    if (!spin_for(&p->done, n, 1)) {
        atomic_store_explicit(&p->caller_sleeping, 1, memory_order_seq_cst);
        uint32_t d;
        while ((d = atomic_load_explicit(&p->done, memory_order_seq_cst)) != n)
            futex_wait(&p->done, d);
        atomic_store_explicit(&p->caller_sleeping, 0, memory_order_seq_cst);
    }
}
