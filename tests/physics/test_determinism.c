/*
 * test_determinism.c -- bitwise reproducibility (dust.h "Determinism";
 * docs/model.md §11, §13 run invariants).
 *
 * Two 400-particle CPE clusters (R_agg = 10 r1) with random velocities
 * (~1 m/s) and spins (~1e7 rad/s) meet at 10 m/s: in 1500 steps at h = 0.05
 * contacts are created and deleted, springs saturate and the neighbour list is
 * rebuilt many times; the contact list spans several SIM_BLOCK blocks, so
 * threads really split the work.  Proves that the full state (positions,
 * velocities, spins), the energy bookkeeping, the counters and the contact
 * list are bitwise identical (memcmp) for threads = 1, 2, 3 and for two
 * reruns with the same thread count.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cluster_util.h"
#include "testlib.h"

/* Slots are summed in blocks of 1024 (SIM_BLOCK, core/engine/layout.h); more
 * than 2 blocks of contacts means the contact pass is split across threads. */
#define SIM_BLOCK_HINT 1024

typedef struct snapshot {
    size_t n, nc;
    double *x, *v, *w;
    int32_t *pairs;
    dust_energy e;
    dust_counters c;
} snapshot;

static int run(int threads, snapshot *out)
{
    memset(out, 0, sizeof *out);
    dust_system sys;
    if (pu_two_clusters(&sys, 10.0, 21u, 1.0, 1e7, 10.0, 0.2e-7))
        return -1;
    dust_effects e = pu_effects("viscoelastic", 1e-13);
    dust_sim *s = NULL;
    dust_status st = pu_sim_new(&s, &sys, &e, 0.05, threads);
    dust_system_free(&sys);
    if (st != DUST_OK)
        return -1;
    if (pu_step(s, 1500)) {
        dust_sim_destroy(&s);
        return -1;
    }
    size_t n = dust_sim_n(s);
    out->n = n;
    out->x = malloc(3 * n * sizeof(double));
    out->v = malloc(3 * n * sizeof(double));
    out->w = malloc(3 * n * sizeof(double));
    memcpy(out->x, dust_sim_positions(s), 3 * n * sizeof(double));
    memcpy(out->v, dust_sim_velocities(s), 3 * n * sizeof(double));
    memcpy(out->w, dust_sim_spins(s), 3 * n * sizeof(double));
    out->nc = dust_sim_contacts(s, NULL, 0);
    out->pairs = malloc((2 * out->nc + 2) * sizeof(int32_t));
    dust_sim_contacts(s, out->pairs, out->nc);
    dust_sim_energy(s, &out->e);
    dust_sim_counters(s, &out->c);
    dust_sim_destroy(&s);
    return 0;
}

static void snap_free(snapshot *s)
{
    free(s->x);
    free(s->v);
    free(s->w);
    free(s->pairs);
}

static int same(const snapshot *a, const snapshot *b)
{
    size_t bytes = 3 * a->n * sizeof(double);
    return a->n == b->n && a->nc == b->nc && memcmp(a->x, b->x, bytes) == 0 && memcmp(a->v, b->v, bytes) == 0 &&
           memcmp(a->w, b->w, bytes) == 0 && memcmp(a->pairs, b->pairs, 2 * a->nc * sizeof(int32_t)) == 0 &&
           memcmp(&a->e, &b->e, sizeof a->e) == 0 && memcmp(&a->c, &b->c, sizeof a->c) == 0;
}

TEST(bitwise_identical_across_threads_and_reruns)
{
    snapshot s1, s2, s3, s2b;
    CHECK(run(1, &s1) == 0);
    CHECK(run(2, &s2) == 0);
    CHECK(run(3, &s3) == 0);
    CHECK(run(2, &s2b) == 0);
    printf("%zu particles, %zu contacts at the end; created %lld, deleted %lld, corrections s/r/t %lld/%lld/%lld, "
           "%lld neighbour-list builds\n",
           s1.n, s1.nc, (long long)s1.c.created, (long long)s1.c.deleted, (long long)s1.c.inel_sliding,
           (long long)s1.c.inel_rolling, (long long)s1.c.inel_twisting, (long long)s1.c.nlist_builds);
    CHECK(s1.n == 800);
    CHECK(s1.c.created > 0 && s1.c.deleted > 0);
    CHECK(s1.c.inel_sliding > 0 && s1.c.inel_rolling > 0 && s1.c.inel_twisting > 0);
    CHECK(s1.c.nlist_builds > 2);
    CHECK(s1.nc > 2 * SIM_BLOCK_HINT);
    CHECK(same(&s1, &s2));
    CHECK(same(&s1, &s3));
    CHECK(same(&s2, &s2b));
    snap_free(&s1);
    snap_free(&s2);
    snap_free(&s3);
    snap_free(&s2b);
}

int main(void)
{
    RUN(bitwise_identical_across_threads_and_reruns);
    return test_summary();
}
