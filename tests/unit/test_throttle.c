/*
 * test_throttle.c -- switching between the team of threads and one thread in
 * the middle of a run (the throttle of core/engine/sim.c) does not change a bit.
 *
 * White box: the test reaches into the simulation (engine/layout.h) to make
 * the throttle probe after every window of steps (period 1), and, in a
 * second run, to flip s->team between the pool and NULL every few steps by
 * hand.  Both runs of the determinism scene of tests/physics (two
 * 400-particle clusters meeting at 10 m/s, 1500 steps, events of every kind)
 * must end bitwise equal to a run on one thread (positions, velocities,
 * spins, energies, counters), and must really have run steps both ways.
 * Speed is not asserted (no test does).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cluster_util.h"
#include "pair_util.h"
#include "engine/layout.h"
#include "testlib.h"

typedef struct final_state {
    size_t n;
    double *x, *v, *w;
    dust_energy e;
    dust_counters c;
} final_state;

static dust_sim *make(int threads)
{
    dust_system sys;
    if (pu_two_clusters(&sys, 10.0, 21u, 1.0, 1e7, 10.0, 0.2e-7))
        return NULL;
    dust_effects e = pu_effects("viscoelastic", 1e-13);
    dust_sim *s = NULL;
    dust_status st = pu_sim_new(&s, &sys, &e, 0.05, threads);
    dust_system_free(&sys);
    return st == DUST_OK ? s : NULL;
}

static void keep(dust_sim *s, final_state *f)
{
    f->n = dust_sim_n(s);
    size_t bytes = 3 * f->n * sizeof(double);
    f->x = malloc(bytes);
    f->v = malloc(bytes);
    f->w = malloc(bytes);
    memcpy(f->x, dust_sim_positions(s), bytes);
    memcpy(f->v, dust_sim_velocities(s), bytes);
    memcpy(f->w, dust_sim_spins(s), bytes);
    dust_sim_energy(s, &f->e);
    dust_sim_counters(s, &f->c);
}

static int same(const final_state *a, const final_state *b)
{
    size_t bytes = 3 * a->n * sizeof(double);
    return a->n == b->n && !memcmp(a->x, b->x, bytes) && !memcmp(a->v, b->v, bytes) && !memcmp(a->w, b->w, bytes) &&
           !memcmp(&a->e, &b->e, sizeof a->e) && !memcmp(&a->c, &b->c, sizeof a->c);
}

static void drop(final_state *f)
{
    free(f->x);
    free(f->v);
    free(f->w);
}

TEST(switching_mid_run_changes_nothing)
{
    final_state ref, probe, flip;
    dust_sim *s = make(1);
    CHECK(s != NULL);
    if (!s)
        return;
    CHECK(!s->thr.on); /* one thread: nothing to throttle */
    CHECK(pu_step(s, 1500) == 0);
    keep(s, &ref);
    dust_sim_destroy(&s);

    /* the throttle itself, probing after every window */
    s = make(2);
    CHECK(s != NULL && s->pool != NULL && s->thr.on);
    if (!s)
        return;
    for (int k = 0; k < 150; k++) {
        s->thr.period = 1; /* keep it probing: every decision resets or doubles it */
        CHECK(pu_step(s, 10) == 0);
    }
    keep(s, &probe);
    printf("throttle with period 1: %lld of 1500 steps on one thread\n", (long long)dust_sim_solo_steps(s));
    CHECK(dust_sim_solo_steps(s) > 0 && dust_sim_solo_steps(s) < 1500);
    dust_sim_destroy(&s);

    /* by hand: the team, then one thread, every 7 steps; throttle off */
    s = make(2);
    CHECK(s != NULL);
    if (!s)
        return;
    dust_sim_set_fixed_threads(s, 1);
    CHECK(!s->thr.on && s->team == s->pool);
    int64_t done = 0;
    for (int k = 0; done < 1500; k++) {
        s->team = (k % 2) ? NULL : s->pool;
        int64_t n = 1500 - done < 7 ? 1500 - done : 7;
        CHECK(pu_step(s, n) == 0);
        done += n;
    }
    keep(s, &flip);
    dust_sim_destroy(&s);

    CHECK(ref.c.created > 0 && ref.c.deleted > 0 && ref.c.inel_sliding > 0);
    CHECK(same(&ref, &probe));
    CHECK(same(&ref, &flip));
    drop(&ref);
    drop(&probe);
    drop(&flip);
}

/* The start needs no timing to check: the throttle begins on one thread
 * (a window to warm up, one measured) and then probes the team (one
 * window), so by the end of the third window it has chosen; before, it
 * began on the team and probed one thread only after THROTTLE_PERIOD_MIN
 * windows, which on a busy machine cost the team's slow steps all that
 * while (bench/shared_machine.sh: the first 2-thread round lost). */
TEST(starts_on_one_thread_and_probes_the_team_at_once)
{
    dust_sim *s = make(2);
    CHECK(s != NULL && s->pool != NULL && s->thr.on);
    if (!s)
        return;
    CHECK(s->team == NULL && s->thr.cur == 0);
    const int64_t window = 16; /* THROTTLE_WINDOW of sim.c */
    CHECK(pu_step(s, (int)(2 * window)) == 0);
    CHECK(dust_sim_solo_steps(s) == 2 * window); /* both windows on one thread */
    CHECK(s->thr.cur == 1 && s->thr.probe > 0);  /* now probing the team */
    CHECK(pu_step(s, (int)window) == 0);
    CHECK(dust_sim_solo_steps(s) == 2 * window);
    CHECK(s->thr.probe == 0 && s->thr.since == 0); /* chosen, whichever was faster */
    CHECK(s->thr.ema[0] > 0.0 && s->thr.ema[1] > 0.0); /* both measured */
    CHECK(s->team == (s->thr.home ? s->pool : NULL));
    /* fixed threads: the team from the first step */
    dust_sim_set_fixed_threads(s, 1);
    CHECK(s->team == s->pool && !s->thr.on);
    dust_sim_set_fixed_threads(s, 0);
    CHECK(s->team == NULL && s->thr.on && s->thr.cur == 0);
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(switching_mid_run_changes_nothing);
    RUN(starts_on_one_thread_and_probes_the_team_at_once);
    return test_summary();
}
