/*
 * test_overlap.c -- badly overlapping initial configurations (issue 5 item 4;
 * docs/model.md §3, §12, §14, §15; dust.h error contract).
 *
 * The engine refuses initial overlaps beyond 3 delta_0 (DUST_EOVERLAP) and
 * (nearly) coincident centres (DUST_ECOINCIDENT) before the first step, and
 * an overlap just inside that limit relaxes physically instead of
 * exploding.  Invariants:
 *   - refused, with the status, a message naming the two particles, and no
 *     simulation: a pair overlapping by 3.5 delta_0, 10 delta_0 and 0.3 r1
 *     (with and without the pair listed as an initial contact); a CPE
 *     aggregate with one particle pushed 5 delta_0 into a bonded neighbour;
 *     two aggregates placed 0.5 r1 into each other; an aggregate with an
 *     extra particle placed on top of one of its particles (coincident);
 *   - a collision scene whose gap is negative (the aggregates would start
 *     inside each other) is refused by dust_scene_resolve, naming setup.gap;
 *   - relaxed, never an explosion: a pair overlapping by 2.9 delta_0 (just
 *     accepted) is pushed apart by the JKR repulsion.  The stored energy
 *     U_N(2.9 delta_0) - U_N(-delta_c) (§3, computed here with an
 *     independent root) exceeds E_break, so the pair separates, and its
 *     final relative speed obeys (1/2) mu v^2 = U_N(2.9 delta_0) -
 *     U_N(-delta_c) within the breaking detection error (5/9) F_c v dt
 *     (§10) plus 1e-3: energy conserved, nothing gained.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "stab_util.h"
#include "testlib.h"

static dust_status try_new(const dust_system *sys, char *err, size_t errlen)
{
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = dust_effects_default();
    p.time_step = 0.02;
    p.threads = 1;
    dust_sim *s = NULL;
    err[0] = '\0';
    dust_status st = dust_sim_new(&s, sys, &p, err, errlen);
    if (s != NULL) {
        dust_sim_destroy(&s);
        if (st != DUST_OK)
            return DUST_EINTERNAL; /* a refusal must not hand out a simulation */
    }
    return st;
}

TEST(overlapping_pair_refused)
{
    dust_pair_constants pc = pu_ice_pc();
    const double overlap[3] = {3.5 * pc.delta0, 10.0 * pc.delta0, 0.3 * pc.ri};
    for (int k = 0; k < 3; k++)
        for (int listed = 0; listed < 2; listed++) {
            dust_system sys;
            CHECK(pu_pair_system(&sys, 2.0 * pc.ri - overlap[k], 0.0, listed) == 0);
            char err[256];
            dust_status st = try_new(&sys, err, sizeof err);
            printf("pair overlapping %.2f delta_0%s: %s (%s)\n", overlap[k] / pc.delta0,
                   listed ? ", listed as a contact" : "", dust_strerror(st), err);
            CHECK(st == DUST_EOVERLAP);
            CHECK(strstr(err, "0") != NULL && strstr(err, "1") != NULL && strstr(err, "overlap") != NULL);
            dust_system_free(&sys);
        }
}

static int cluster(dust_system *sys)
{
    return pu_cluster(sys, 4.0, 9u, 0.0, 0.0);
}

TEST(overlapping_aggregates_refused)
{
    dust_pair_constants pc = pu_ice_pc();
    char err[256];

    /* one particle pushed into a bonded neighbour */
    dust_system a;
    CHECK(cluster(&a) == 0);
    CHECK(try_new(&a, err, sizeof err) == DUST_OK); /* the builder's aggregate itself is fine */
    int32_t i = a.contacts[0], j = a.contacts[1];
    double dx[3], d = 0.0;
    for (int c = 0; c < 3; c++) {
        dx[c] = a.x[3 * j + c] - a.x[3 * i + c];
        d += dx[c] * dx[c];
    }
    d = sqrt(d);
    for (int c = 0; c < 3; c++)
        a.x[3 * j + c] -= 4.0 * pc.delta0 * dx[c] / d; /* delta_0 -> 5 delta_0 */
    dust_status st = try_new(&a, err, sizeof err);
    printf("aggregate with a bond pushed to 5 delta_0: %s (%s)\n", dust_strerror(st), err);
    CHECK(st == DUST_EOVERLAP);

    dust_system_free(&a);

    /* an extra free particle on top of an aggregate particle */
    dust_system b, c;
    CHECK(cluster(&b) == 0);
    CHECK(dust_system_alloc(&c, b.n + 1, b.n_contacts) == DUST_OK);
    c.n_materials = 1;
    c.materials[0] = b.materials[0];
    memcpy(c.x, b.x, 3 * b.n * sizeof(double));
    memcpy(c.contacts, b.contacts, 2 * b.n_contacts * sizeof(int32_t));
    memcpy(&c.x[3 * b.n], &b.x[3 * (b.n / 2)], 3 * sizeof(double));
    st = try_new(&c, err, sizeof err);
    printf("aggregate with a particle on top of another: %s (%s)\n", dust_strerror(st), err);
    CHECK(st == DUST_ECOINCIDENT);
    dust_system_free(&b);
    dust_system_free(&c);

    /* two aggregates 0.5 r1 inside each other */
    dust_system two;
    CHECK(pu_two_clusters(&two, 4.0, 9u, 0.0, 0.0, 0.0, -0.5 * pc.ri) == 0);
    st = try_new(&two, err, sizeof err);
    printf("two aggregates 0.5 r1 into each other: %s (%s)\n", dust_strerror(st), err);
    CHECK(st == DUST_EOVERLAP || st == DUST_ECOINCIDENT);
    dust_system_free(&two);
}

TEST(negative_collision_gap_refused)
{
    dust_scene sc = su_collision_scene(5.0, 10.0, 0.0, 1u, 0.02);
    sc.collision.gap = -0.5 * sc.material.radius;
    char err[256] = "";
    dust_status st = dust_scene_resolve(&sc, err, sizeof err);
    printf("collision scene with gap -0.5 r1: %s (%s)\n", dust_strerror(st), err);
    CHECK(st == DUST_EINVAL);
    CHECK(strstr(err, "setup.gap") != NULL);
    dust_job *j = NULL;
    sc.collision.gap = -0.5 * sc.material.radius;
    CHECK(dust_job_new(&j, &sc, 1, err, sizeof err) == DUST_EINVAL && j == NULL);
}

TEST(just_inside_the_limit_relaxes)
{
    dust_pair_constants pc = pu_ice_pc();
    double D = 2.9, h = 0.02, dt = h * pu_ice_tc();
    double fcdc = pc.fc * pc.deltac;
    double stored = (pu_un_over_fcdc(pu_jkr_q(D)) - 4.0 / 45.0) * fcdc; /* U_N(2.9 delta_0) - U_N(-delta_c) */
    CHECK(stored > 1.542585 * fcdc - 4.0 / 45.0 * fcdc); /* more than enough to break from equilibrium */
    double v_exp = sqrt(2.0 * stored / pc.mu);
    for (int listed = 0; listed < 2; listed++) {
        dust_system sys;
        CHECK(pu_pair_system(&sys, 2.0 * pc.ri - D * pc.delta0, 0.0, listed) == 0);
        dust_effects e = pu_effects("none", 0.0);
        dust_sim *s = NULL;
        CHECK(pu_sim_new(&s, &sys, &e, h, 1) == DUST_OK);
        dust_system_free(&sys);
        if (!s)
            return;
        int finite = 1;
        dust_counters c;
        for (int n = 0; n < 20000; n++) {
            CHECK(pu_step(s, 1) == 0);
            const double *v = dust_sim_velocities(s);
            for (int k = 0; k < 6; k++)
                finite &= isfinite(v[k]);
            dust_sim_counters(s, &c);
            if (c.deleted > 0)
                break;
        }
        const double *v = dust_sim_velocities(s);
        double vrel = v[3] - v[0];
        double tol = ((5.0 / 9.0) * pc.fc * vrel * dt + 1e-3 * stored) / (pc.mu * v_exp);
        printf("pair overlapping 2.9 delta_0%s: separated %s, relative speed %.5f m/s (expected %.5f from the "
               "stored energy, tolerance %.5f)\n",
               listed ? " (listed contact)" : " (no initial contact)", c.deleted > 0 ? "yes" : "no", vrel, v_exp, tol);
        CHECK(finite);
        CHECK(c.deleted == 1);
        CHECK_NEAR(vrel, v_exp, tol);
        dust_sim_destroy(&s);
    }
}

int main(void)
{
    RUN(overlapping_pair_refused);
    RUN(overlapping_aggregates_refused);
    RUN(negative_collision_gap_refused);
    RUN(just_inside_the_limit_relaxes);
    return test_summary();
}
