/*
 * pool.h -- the team of threads that runs the passes of a time step
 * (private to core/).
 *
 * Why not OpenMP.  A step is a handful of parallel passes of 0.1-3 ms each.
 * libgomp makes idle threads spin for about 300 000 iterations before they
 * sleep, and it reads that choice (OMP_WAIT_POLICY, GOMP_SPINCOUNT) once when
 * the library loads, before main: a program cannot change it for itself.  On
 * a machine shared with other work a spinning thread holds a core that the
 * thread it waits for needs, and a static split of the work makes every pass
 * as slow as its most descheduled thread: with one other CPU-bound process on
 * two cores, two OpenMP threads ran 2.1 times slower than one.
 *
 * What this team does instead:
 *   - work is cut into chunks of fixed boundaries (blocks of slots, ranges of
 *     particles), and threads claim them one at a time from a shared counter,
 *     so a thread that the kernel deschedules holds up one chunk, not a
 *     fixed share of the pass.  The result of a chunk does not depend on which
 *     thread runs it, and every sum across chunks is taken by the caller in
 *     chunk order afterwards: results stay bitwise identical for any number of
 *     threads (engine/layout.h);
 *   - a waiting thread spins for at most POOL_SPIN_NS (about the cost of a
 *     sleep and wake-up, the classic 2-competitive choice) and then sleeps on
 *     a futex, so it gives its core away when the wait is long;
 *   - the caller of pool_for is a member of the team: a pool of T threads
 *     starts T - 1 workers.
 * Only libc (POSIX threads, C11 atomics, the Linux futex system call; other
 * systems yield instead of sleeping).
 */
#ifndef DUST_POOL_H
#define DUST_POOL_H
#include <stddef.h>

typedef struct sim_pool sim_pool;

/* fn(ctx, c) does chunk c of a pass. */
typedef void (*pool_chunk_fn)(void *ctx, size_t chunk);

/* A team of `threads` (>= 2) threads: 0, or -1 when the workers cannot be
 * started (nothing is left running then). */
int pool_new(sim_pool **out, int threads);

/* Stops and joins the workers; NULLs *p.  NULL is fine. */
void pool_destroy(sim_pool **p);

/* Runs fn(ctx, c) for every c in [0, nchunks) on the team and returns when
 * all are done.  p == NULL runs them in order on the calling thread.  Not
 * reentrant: one pool_for at a time per pool, from one thread. */
void pool_for(sim_pool *p, size_t nchunks, pool_chunk_fn fn, void *ctx);

/* Number of threads (1 for NULL). */
int pool_threads(const sim_pool *p);
#endif
