/*
 * test_collision_e2e.c -- whole runs through the job API (docs/model.md §12,
 * §15, §16) on small aggregates and on two-particle scenes.
 *
 * Proves, for head-on collisions of R_agg/r1 = 6 aggregates (N = 86 each)
 * at 1, 5 and 20 m/s (ice, no damping, h = 0.02, default stopping rule):
 *   - the run ends "decided", with finite energies and N_lar in
 *     [N_tar, N_tar + N_pro]; slow collisions of such small aggregates
 *     stick (§1: small aggregates stick, the bouncing barrier needs size);
 *   - the result record is consistent (fragment sizes sum to N, largest[0]
 *     is N_lar, f_gro and the class follow §16, dt = h t_c);
 *   - momentum stays zero to round-off and the energy balance of §12
 *     closes: |E_tot(end) - E_tot(0)| < 0.5% of the initial kinetic energy
 *     at h = 0.02 (with the §8 exact-drop booking of the inelastic
 *     corrections it was 5%; the trapezoid booking of engine/contact_pass.c brings
 *     it to ~1e-3).  The residual comes from contact creation and breaking
 *     at step boundaries (§10) and is first order in dt: halving h at least
 *     1.6x smaller;
 * for pair scenes (h = 0.01): bouncing at 10 m/s with restitution
 * e = 0.8034 within 0.01 (§13.3), sticking at 5 m/s (below 5.9545 m/s);
 * and that slicing dust_job_advance into small calls changes nothing
 * (bitwise) while dust_job_progress reports consistently.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

static dust_scene coll_scene(double radius, double v, uint64_t seed)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.seed = seed;
    sc.collision.aggregate.radius_over_r1 = radius;
    /* h = 0.02, not the default 0.05: the energy tolerances below are stated
     * for it (the balance error of contact events is first order in dt) */
    sc.time_step = 0.02;
    return sc;
}

/* Runs a scene to its end in chunks of `chunk` steps. */
static dust_status run_scene(const dust_scene *sc, int64_t chunk, dust_job **job_out, dust_result *r)
{
    char err[256];
    dust_job *job = NULL;
    dust_status st = dust_job_new(&job, sc, 1, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "  job_new: %s\n", err);
        return st;
    }
    bool fin = false;
    while (!fin) {
        st = dust_job_advance(job, chunk, &fin, err, sizeof err);
        if (st != DUST_OK) {
            fprintf(stderr, "  advance: %s\n", err);
            dust_job_destroy(&job);
            return st;
        }
    }
    st = dust_job_result(job, r, err, sizeof err);
    if (job_out)
        *job_out = job;
    else
        dust_job_destroy(&job);
    return st;
}

static double energy_sum(const dust_energy *e)
{
    return e->kin_trans + e->kin_rot + e->u_normal + e->u_sliding + e->u_rolling + e->u_twisting + e->formed +
           e->broken + e->inel_sliding + e->inel_rolling + e->inel_twisting + e->damping;
}

static int energy_finite(const dust_energy *e)
{
    return isfinite(energy_sum(e)) && isfinite(e->total);
}

/* Checks of one finished collision; returns the relative energy error. */
static double check_collision_result(const dust_job *job, const dust_result *r, double v)
{
    const dust_scene *sc = dust_job_scene(job);
    const dust_sim *s = dust_job_sim(job);
    CHECK(r->stopped_because != DUST_STOP_NONE);
    CHECK(r->n_total == r->n_target + r->n_projectile);
    CHECK(r->aggregates[0].n == r->n_target && r->aggregates[1].n == r->n_projectile);
    CHECK(r->aggregates[0].components == 1 && r->aggregates[1].components == 1);
    CHECK(r->n_largest >= 1 && r->n_largest <= r->n_total);
    size_t sum = 0, mono = 0;
    for (size_t c = 0; c < r->n_fragments; c++) {
        sum += r->fragments[c];
        mono += r->fragments[c] == 1;
        if (c > 0)
            CHECK(r->fragments[c] <= r->fragments[c - 1]);
    }
    CHECK(sum == r->n_total);
    CHECK(mono == r->n_monomers);
    CHECK(r->largest[0].size == r->n_largest);
    CHECK_CLOSE(r->f_gro, ((double)r->n_largest - (double)r->n_target) / (double)r->n_projectile, 1e-15);
    dust_outcome want = r->f_gro > 0.5 ? DUST_OUTCOME_STICKING
                        : r->f_gro < 0.0 ? DUST_OUTCOME_FRAGMENTATION
                                         : DUST_OUTCOME_BOUNCING;
    CHECK(r->outcome == want);
    CHECK_CLOSE(r->dt, sc->time_step * r->t_c, 1e-15);
    CHECK_CLOSE(r->t_c, dust_time_unit(&sc->material), 1e-15);
    CHECK_CLOSE(r->time, (double)r->steps * r->dt, 1e-9);
    CHECK(r->time <= sc->stop.max_time + r->dt);
    CHECK(energy_finite(&r->energy_initial) && energy_finite(&r->energy_final));
    /* total is the sum of its terms */
    CHECK_NEAR(r->energy_final.total, energy_sum(&r->energy_final), 1e-9 * fabs(r->energy_final.u_normal));
    /* the initial state: kinetic energy of the two aggregates */
    const double m = dust_sim_mass(s, 0);
    const double na = (double)r->n_target, nb = (double)r->n_projectile;
    const double ekin0 = 0.5 * m * (na * pow(v * nb / (na + nb), 2) + nb * pow(v * na / (na + nb), 2));
    CHECK_CLOSE(r->energy_initial.kin_trans, ekin0, 1e-12);
    CHECK(r->energy_initial.formed == 0.0 && r->energy_initial.broken == 0.0);
    /* momentum */
    const double *vel = dust_sim_velocities(s);
    double p[3] = {0, 0, 0};
    for (size_t i = 0; i < r->n_total; i++)
        for (int d = 0; d < 3; d++)
            p[d] += dust_sim_mass(s, i) * vel[3 * i + d];
    for (int d = 0; d < 3; d++)
        CHECK(fabs(p[d]) < 1e-10 * m * v * (double)r->n_total);
    if (r->n_fragments == 1)
        for (int d = 0; d < 3; d++)
            CHECK(fabs(r->largest[0].com_velocity[d]) < 1e-10 * v);
    CHECK(r->coordination_initial > 4.0 && r->coordination_initial < 7.0);
    return (r->energy_final.total - r->energy_initial.total) / ekin0;
}

TEST(collisions_small_aggregates)
{
    const double vs[3] = {1.0, 5.0, 20.0};
    for (int k = 0; k < 3; k++) {
        dust_scene sc = coll_scene(6, vs[k], 3);
        dust_job *job = NULL;
        dust_result r;
        dust_status st = run_scene(&sc, 100000, &job, &r);
        CHECK(st == DUST_OK);
        if (st != DUST_OK)
            continue;
        double de = check_collision_result(job, &r, vs[k]);
        printf("R/r1 6, v %4.1f m/s: N %zu, N_lar %zu, f_gro %.3f, %s, %zu fragments, %s after %lld steps "
               "(%.2f T_R); dE_tot/E_kin0 = %+.3e; contacts created %lld, deleted %lld\n",
               vs[k], r.n_total, r.n_largest, r.f_gro, dust_outcome_name(r.outcome), r.n_fragments,
               dust_stop_reason_name(r.stopped_because), (long long)r.steps,
               r.time / dust_scene_crossing_time(dust_job_scene(job)), de, (long long)r.counters.created,
               (long long)r.counters.deleted);
        CHECK(fabs(de) < 0.005);
        CHECK(r.stopped_because == DUST_STOP_DECIDED);
        if (vs[k] <= 5.0) {
            CHECK(r.outcome == DUST_OUTCOME_STICKING);
            CHECK(r.n_largest == r.n_total);
        }
        CHECK(r.counters.created > 0);
        dust_result_free(&r);
        CHECK(r.fragments == NULL);
        dust_job_destroy(&job);
        CHECK(job == NULL);
    }
}

TEST(energy_error_first_order_in_dt)
{
    double de[2];
    const double h[2] = {0.02, 0.01};
    for (int k = 0; k < 2; k++) {
        dust_scene sc = coll_scene(6, 5.0, 4);
        sc.time_step = h[k];
        /* same physical stop time for both: the max_time default does not
         * depend on h; stop there so both cover the same interval */
        sc.stop.when_decided = false;
        sc.stop.max_time = 2.5 * 6.0 * sc.material.radius / 5.0;
        dust_job *job = NULL;
        dust_result r;
        dust_status st = run_scene(&sc, 100000, &job, &r);
        CHECK(st == DUST_OK);
        if (st != DUST_OK)
            return;
        de[k] = check_collision_result(job, &r, 5.0);
        dust_result_free(&r);
        dust_job_destroy(&job);
    }
    printf("energy error at h 0.02: %+.3e, at h 0.01: %+.3e (ratio %.2f)\n", de[0], de[1], de[0] / de[1]);
    CHECK(fabs(de[1]) * 1.6 <= fabs(de[0]));
}

TEST(pair_restitution_and_sticking)
{
    /* bouncing at 10 m/s */
    dust_scene sc = dust_scene_default();
    sc.pair.relative_velocity = 10.0;
    sc.time_step = 0.01;
    dust_job *job = NULL;
    dust_result r;
    CHECK(run_scene(&sc, 1000000, &job, &r) == DUST_OK);
    printf("pair 10 m/s: stuck %d, v_after %.5f m/s, e %.5f (expected 0.8034), %s, %s\n", (int)r.stuck,
           r.relative_velocity_after, r.restitution, dust_outcome_name(r.outcome),
           dust_stop_reason_name(r.stopped_because));
    CHECK(!r.stuck);
    CHECK(r.n_target == 1 && r.n_projectile == 1 && r.n_total == 2);
    CHECK(r.n_fragments == 2 && r.n_monomers == 2);
    CHECK(r.outcome == DUST_OUTCOME_BOUNCING);
    CHECK_NEAR(r.restitution, 0.8034, 0.01);
    CHECK_CLOSE(r.relative_velocity_after, r.restitution * 10.0, 1e-12);
    CHECK(r.stopped_because == DUST_STOP_DECIDED);
    CHECK(r.counters.created == 1 && r.counters.deleted == 1);
    /* the two fragments' COM velocities are the particles' own, opposite */
    CHECK_CLOSE(r.largest[0].com_velocity[0], -r.largest[1].com_velocity[0], 1e-12);
    dust_result_free(&r);
    dust_job_destroy(&job);

    /* sticking at 5 m/s */
    sc.pair.relative_velocity = 5.0;
    CHECK(run_scene(&sc, 1000000, &job, &r) == DUST_OK);
    printf("pair 5 m/s: stuck %d, v_after %.3e m/s, e %.3f, %s, %s\n", (int)r.stuck, r.relative_velocity_after,
           r.restitution, dust_outcome_name(r.outcome), dust_stop_reason_name(r.stopped_because));
    CHECK(r.stuck);
    CHECK(r.restitution == 0.0);
    CHECK(r.n_largest == 2 && r.outcome == DUST_OUTCOME_STICKING);
    /* undamped, the bound pair keeps oscillating (§13.3) with at most the
     * approach speed */
    CHECK(fabs(r.relative_velocity_after) <= 5.0);
    dust_result_free(&r);
    dust_job_destroy(&job);
}

TEST(advance_slicing_is_invisible)
{
    dust_scene sc = coll_scene(4, 10.0, 9);
    dust_job *a = NULL, *b = NULL;
    dust_result ra, rb;
    CHECK(run_scene(&sc, -1, &a, &ra) == DUST_OK); /* one call, no limit */
    char err[256];
    CHECK(dust_job_new(&b, &sc, 1, err, sizeof err) == DUST_OK);
    if (!a || !b)
        return;
    bool fin = false;
    dust_progress pg, prev;
    dust_job_progress(b, &prev);
    CHECK(prev.step == 0 && !prev.finished && prev.max_steps > 0);
    CHECK(prev.n_fragments == 2 && prev.n_largest == ra.n_target);
    int calls = 0, monotone = 1;
    while (!fin) {
        CHECK(dust_job_advance(b, 37, &fin, err, sizeof err) == DUST_OK);
        dust_job_progress(b, &pg);
        monotone &= pg.step > prev.step && pg.step <= pg.max_steps && pg.time >= prev.time;
        monotone &= pg.step - prev.step <= 37;
        prev = pg;
        calls++;
    }
    CHECK(monotone);
    CHECK(pg.finished);
    CHECK(dust_job_advance(b, 10, &fin, err, sizeof err) == DUST_OK && fin); /* finished: a no-op */
    CHECK(dust_job_advance(b, 0, &fin, err, sizeof err) == DUST_OK);
    CHECK(dust_job_result(b, &rb, err, sizeof err) == DUST_OK);
    CHECK(ra.steps == rb.steps);
    CHECK(ra.stopped_because == rb.stopped_because);
    CHECK(ra.n_largest == rb.n_largest);
    const dust_sim *sa = dust_job_sim(a), *sb = dust_job_sim(b);
    size_t n = dust_sim_n(sa);
    CHECK(memcmp(dust_sim_positions(sa), dust_sim_positions(sb), 3 * n * sizeof(double)) == 0);
    CHECK(memcmp(dust_sim_velocities(sa), dust_sim_velocities(sb), 3 * n * sizeof(double)) == 0);
    CHECK(memcmp(&ra.energy_final, &rb.energy_final, sizeof ra.energy_final) == 0);
    printf("slicing: %d calls of 37 steps reproduce the single-call run of %lld steps (%s)\n", calls,
           (long long)ra.steps, dust_stop_reason_name(ra.stopped_because));
    dust_result_free(&ra);
    dust_result_free(&rb);
    dust_job_destroy(&a);
    dust_job_destroy(&b);
}

TEST(job_refusals)
{
    char err[256];
    dust_job *job = (dust_job *)&err; /* must be reset to NULL on failure */
    dust_scene sc = coll_scene(6, 5.0, 1);
    sc.time_step = 0.5;
    CHECK(dust_job_new(&job, &sc, 1, err, sizeof err) == DUST_ESTABILITY);
    CHECK(job == NULL);
    CHECK(strstr(err, "stability limit") != NULL);
    sc = coll_scene(6, -1.0, 1);
    CHECK(dust_job_new(&job, &sc, 1, err, sizeof err) == DUST_EINVAL);
    dust_job_destroy(&job); /* NULL: harmless */
}

int main(void)
{
    RUN(collisions_small_aggregates);
    RUN(energy_error_first_order_in_dt);
    RUN(pair_restitution_and_sticking);
    RUN(advance_slicing_is_invisible);
    RUN(job_refusals);
    return test_summary();
}
