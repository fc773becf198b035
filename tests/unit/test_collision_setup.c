/*
 * test_collision_setup.c -- the collision and pair set-ups (docs/model.md §15)
 * and scene resolution (defaults, ranges, stability; dust.h).
 *
 * Proves: the smallest surface gap between target and projectile equals g
 * to 1e-12 (relative), head-on and oblique, checked by brute force over all
 * pairs; the projectile sits on +x, shifted by the impact parameter along y;
 * the velocities follow §15 and the total momentum is zero to round-off;
 * the target and projectile are exactly the aggregates of streams (seed, 0)
 * and (seed, 1); contacts of B are offset by N_A; the pair set-up; the
 * resolved defaults and the refusals (stability limit, bad velocity, too
 * large an impact parameter).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

static dust_scene collision_scene(double radius, double v, uint64_t seed)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.seed = seed;
    sc.collision.aggregate.radius_over_r1 = radius;
    return sc;
}

/* min over a in A, b in B of |x_a - x_b| - 2 r1, by brute force */
static double brute_gap(const dust_system *s, double r1, size_t *pair_a, size_t *pair_b)
{
    double best = INFINITY;
    for (size_t a = 0; a < s->n_target; a++)
        for (size_t b = s->n_target; b < s->n; b++) {
            double d2 = 0.0;
            for (int k = 0; k < 3; k++) {
                double e = s->x[3 * a + k] - s->x[3 * b + k];
                d2 += e * e;
            }
            double g = sqrt(d2) - 2.0 * r1;
            if (g < best) {
                best = g;
                *pair_a = a;
                *pair_b = b;
            }
        }
    return best;
}

static void check_collision(double radius, double b_over_r1, double gap_over_r1, uint64_t seed, bool differ)
{
    dust_scene sc = collision_scene(radius, 3.0, seed);
    const double r1 = sc.material.radius;
    sc.collision.impact_parameter = b_over_r1 * r1;
    if (gap_over_r1 >= 0.0)
        sc.collision.gap = gap_over_r1 * r1;
    if (differ) {
        sc.collision.projectile_differs = true;
        sc.collision.projectile.radius_over_r1 = 0.6 * radius;
        sc.collision.projectile.filling_factor = 0.3;
        sc.collision.projectile.spacing = DUST_SPACING_TOUCHING;
    }
    char err[256];
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_OK);
    dust_system s;
    dust_aggregate_report ra, rb;
    dust_status st = dust_collision_build(&sc, &s, &ra, &rb, err, sizeof err);
    CHECK(st == DUST_OK);
    if (st != DUST_OK) {
        fprintf(stderr, "  %s\n", err);
        return;
    }
    const double g = sc.collision.gap;

    /* the aggregates are those of streams 0 and 1 */
    dust_system a, b;
    dust_rng rng;
    dust_rng_seed(&rng, seed, 0);
    CHECK(dust_cpe_build(&sc.collision.aggregate, &sc.material, &rng, &a, NULL, NULL, 0) == DUST_OK);
    dust_rng_seed(&rng, seed, 1);
    CHECK(dust_cpe_build(differ ? &sc.collision.projectile : &sc.collision.aggregate, &sc.material, &rng, &b, NULL,
                         NULL, 0) == DUST_OK);
    CHECK(s.n_target == a.n && s.n_projectile == b.n && s.n == a.n + b.n);
    CHECK(s.n_contacts == a.n_contacts + b.n_contacts);
    CHECK(ra.n == a.n && rb.n == b.n);
    CHECK(memcmp(s.x, a.x, 3 * a.n * sizeof *a.x) == 0);
    CHECK(memcmp(s.contacts, a.contacts, 2 * a.n_contacts * sizeof *a.contacts) == 0);
    int contacts_ok = 1;
    for (size_t c = 0; c < b.n_contacts; c++) {
        contacts_ok &= s.contacts[2 * (a.n_contacts + c)] == b.contacts[2 * c] + (int32_t)a.n;
        contacts_ok &= s.contacts[2 * (a.n_contacts + c) + 1] == b.contacts[2 * c + 1] + (int32_t)a.n;
    }
    CHECK(contacts_ok);

    /* B is A's rigid translate by (X, b_imp, 0), X > 0 */
    double shift = s.x[3 * a.n] - b.x[0];
    int rigid = 1;
    for (size_t i = 0; i < b.n; i++) {
        rigid &= fabs(s.x[3 * (a.n + i)] - b.x[3 * i] - shift) <= 1e-12 * radius * r1;
        rigid &= s.x[3 * (a.n + i) + 1] == b.x[3 * i + 1] + sc.collision.impact_parameter;
        rigid &= s.x[3 * (a.n + i) + 2] == b.x[3 * i + 2];
    }
    CHECK(rigid);
    CHECK(shift > 0.0);

    /* the smallest surface gap is g */
    size_t pa = 0, pb = 0;
    double gmin = brute_gap(&s, r1, &pa, &pb);
    if (g > 0.0)
        CHECK_CLOSE(gmin, g, 1e-12);
    else
        CHECK_NEAR(gmin, 0.0, 1e-12 * r1);
    printf("R/r1 %g, b %g r1, g %g r1%s: N_A %zu, N_B %zu, smallest gap %.15g r1 (pair %zu-%zu)\n", radius, b_over_r1,
           g / r1, differ ? ", projectile differs" : "", a.n, b.n, gmin / r1, pa, pb);

    /* velocities and momentum */
    const double v = sc.collision.relative_velocity;
    const double ntot = (double)s.n;
    int vel_ok = 1;
    double px = 0.0, py = 0.0, pz = 0.0;
    for (size_t i = 0; i < s.n; i++) {
        double want = i < a.n ? v * (double)b.n / ntot : -v * (double)a.n / ntot;
        vel_ok &= s.v[3 * i] == want && s.v[3 * i + 1] == 0.0 && s.v[3 * i + 2] == 0.0;
        vel_ok &= s.w[3 * i] == 0.0 && s.w[3 * i + 1] == 0.0 && s.w[3 * i + 2] == 0.0;
        px += s.v[3 * i];
        py += s.v[3 * i + 1];
        pz += s.v[3 * i + 2];
    }
    CHECK(vel_ok);
    CHECK(fabs(px) <= 1e-12 * v * ntot);
    CHECK(py == 0.0 && pz == 0.0);
    /* relative velocity of the two centres of mass is v */
    CHECK_CLOSE(v * (double)b.n / ntot + v * (double)a.n / ntot, v, 1e-15);

    /* centres of mass: A at the origin, B at (X, b_imp, 0) */
    double ca[3] = {0, 0, 0}, cb[3] = {0, 0, 0};
    for (size_t i = 0; i < a.n; i++)
        for (int k = 0; k < 3; k++)
            ca[k] += s.x[3 * i + k] / (double)a.n;
    for (size_t i = a.n; i < s.n; i++)
        for (int k = 0; k < 3; k++)
            cb[k] += s.x[3 * i + k] / (double)b.n;
    for (int k = 0; k < 3; k++)
        CHECK(fabs(ca[k]) < 1e-12 * r1);
    CHECK_NEAR(cb[1], sc.collision.impact_parameter, 1e-12 * r1);
    CHECK_NEAR(cb[2], 0.0, 1e-12 * r1);
    CHECK(s.n_materials == 1);
    dust_system_free(&a);
    dust_system_free(&b);
    dust_system_free(&s);
}

TEST(collision_head_on)
{
    check_collision(8, 0.0, -1.0, 1, false);
    check_collision(12, 0.0, -1.0, 7, false);
}

TEST(collision_oblique_and_gaps)
{
    check_collision(8, 5.0, -1.0, 2, false);
    check_collision(10, 14.0, 1.0, 3, false);
    check_collision(8, -3.0, 0.1, 4, false);
    check_collision(8, 0.0, 0.0, 5, false); /* touching */
}

TEST(collision_projectile_differs)
{
    check_collision(10, 2.0, -1.0, 6, true);
}

TEST(collision_refusals)
{
    char err[256];
    dust_scene sc = collision_scene(6, 2.0, 1);
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_OK);
    sc.collision.impact_parameter = 20.0 * sc.material.radius; /* 2 R_agg + 2 r1 + g < 20 r1 */
    dust_system s;
    CHECK(dust_collision_build(&sc, &s, NULL, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "impact_parameter") != NULL);
    sc.collision.impact_parameter = 0.0;
    sc.collision.gap = NAN; /* unresolved */
    CHECK(dust_collision_build(&sc, &s, NULL, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.gap") != NULL);
}

TEST(pair_setup)
{
    dust_scene sc = dust_scene_default();
    sc.pair.relative_velocity = 6.5;
    sc.pair.spin_j[2] = 1e6;
    char err[256];
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_OK);
    const double r1 = sc.material.radius, tc = dust_time_unit(&sc.material);
    CHECK_CLOSE(sc.pair.gap, 6.5 * sc.time_step * tc * 10.5, 1e-15); /* touching at mid-step */
    dust_system s;
    CHECK(dust_pair_build(&sc, &s, err, sizeof err) == DUST_OK);
    CHECK(s.n == 2 && s.n_contacts == 0 && s.n_target == 1 && s.n_projectile == 1);
    CHECK(s.x[0] == 0.0 && s.x[1] == 0.0 && s.x[2] == 0.0);
    CHECK_CLOSE(s.x[3], 2.0 * r1 + sc.pair.gap, 1e-15);
    CHECK(s.x[4] == 0.0 && s.x[5] == 0.0);
    CHECK(s.v[0] == 3.25 && s.v[3] == -3.25);
    CHECK(s.v[1] == 0.0 && s.v[2] == 0.0 && s.v[4] == 0.0 && s.v[5] == 0.0);
    CHECK(s.w[5] == 1e6 && s.w[2] == 0.0);
    CHECK(s.n_materials == 1);
    dust_system_free(&s);

    /* with an offset the pair still flies `gap` before touching */
    sc.pair.offset = 0.6 * r1;
    CHECK(dust_pair_build(&sc, &s, err, sizeof err) == DUST_OK);
    CHECK(s.x[4] == 0.6 * r1);
    double xt = s.x[3] - sc.pair.gap; /* x separation at touching */
    CHECK_CLOSE(sqrt(xt * xt + s.x[4] * s.x[4]), 2.0 * r1, 1e-14);
    dust_system_free(&s);
}

TEST(scene_defaults_and_resolve)
{
    dust_scene sc = dust_scene_default();
    CHECK(sc.kind == DUST_SETUP_PAIR);
    CHECK(strcmp(sc.material_name, "ice") == 0);
    CHECK(isnan(sc.time_step) && isnan(sc.pair.gap) && isnan(sc.collision.gap) && isnan(sc.stop.max_time));
    CHECK(sc.stop.when_decided);
    CHECK(sc.collision.seed == 1);
    CHECK(sc.collision.aggregate.radius_over_r1 == 10.0 && sc.collision.aggregate.filling_factor == 0.4);
    CHECK(sc.collision.aggregate.spacing == DUST_SPACING_EQUILIBRIUM);
    CHECK(strcmp(sc.effects.name[DUST_KIND_DAMPING], "none") == 0);

    char err[256];
    dust_scene c = collision_scene(30, 2.0, 1);
    CHECK(dust_scene_resolve(&c, err, sizeof err) == DUST_OK);
    const double r1 = c.material.radius, tr = 30.0 * r1 / 2.0, tt = 0.5 * r1 / 2.0;
    CHECK(c.time_step == 0.05); /* the default chosen from docs/accuracy.md */
    CHECK(c.creation == DUST_CREATION_SUBSTEP);
    CHECK_CLOSE(c.collision.gap, 0.5 * r1, 1e-15);
    CHECK_CLOSE(dust_scene_crossing_time(&c), tr, 1e-15);
    CHECK_CLOSE(dust_scene_touch_time(&c), tt, 1e-15);
    CHECK_CLOSE(c.stop.max_time, tt + 10.0 * tr, 1e-15);
    CHECK_CLOSE(c.stop.min_time, tt + 2.0 * tr, 1e-15);
    CHECK_CLOSE(c.stop.check_interval, 0.01 * tr, 1e-15);
    CHECK_CLOSE(c.stop.quiet_window, 0.5 * tr, 1e-15);
    CHECK_CLOSE(c.stop.separation_gap, 0.5 * r1, 1e-15);
    /* idempotent */
    dust_scene again = c;
    CHECK(dust_scene_resolve(&again, err, sizeof err) == DUST_OK);
    CHECK(memcmp(&again, &c, sizeof c) == 0);
    /* set fields are kept */
    dust_scene k = collision_scene(10, 2.0, 1);
    k.stop.max_time = 1e-6;
    k.time_step = 0.01;
    CHECK(dust_scene_resolve(&k, err, sizeof err) == DUST_OK);
    CHECK(k.stop.max_time == 1e-6 && k.time_step == 0.01);

    /* pair: T_R = r1 / v */
    dust_scene p = dust_scene_default();
    p.pair.relative_velocity = 4.0;
    CHECK(dust_scene_resolve(&p, err, sizeof err) == DUST_OK);
    CHECK_CLOSE(dust_scene_crossing_time(&p), r1 / 4.0, 1e-15);
    CHECK_CLOSE(p.stop.max_time, p.pair.gap / 4.0 + 10.0 * r1 / 4.0, 1e-15);
}

TEST(scene_refusals)
{
    char err[256];
    dust_scene sc = collision_scene(10, 2.0, 1);
    sc.time_step = 0.5;
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_ESTABILITY);
    CHECK(strstr(err, "time_step 0.5 t_c exceeds the stability limit") != NULL);
    printf("refusal: %s\n", err);
    sc = collision_scene(10, 2.0, 1);
    sc.time_step = -0.01;
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    sc = collision_scene(10, 0.0, 1);
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.relative_velocity") != NULL);
    sc = collision_scene(10, INFINITY, 1);
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    sc = collision_scene(10, 2.0, 1);
    sc.collision.aggregate.filling_factor = 1.2;
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.aggregate.filling_factor must be in (0, 0.74], got 1.2") != NULL);
    sc = collision_scene(10, 2.0, 1);
    sc.collision.projectile_differs = true;
    sc.collision.projectile.radius_over_r1 = 0.0;
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.projectile.radius_over_r1") != NULL);
    sc = collision_scene(10, 2.0, 1);
    sc.stop.max_time = -1.0;
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "stop.max_time") != NULL);
    sc = collision_scene(10, 2.0, 1);
    sc.collision.gap = -1e-9;
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_EINVAL);
    dust_scene p = dust_scene_default(); /* velocity unset */
    CHECK(dust_scene_resolve(&p, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.relative_velocity") != NULL);
    p.pair.relative_velocity = 1.0;
    strcpy(p.effects.name[DUST_KIND_ROLLING], "nonsense");
    CHECK(dust_scene_resolve(&p, err, sizeof err) == DUST_EINVAL);
    p = dust_scene_default();
    p.pair.relative_velocity = 1.0;
    p.material.radius = -1.0;
    CHECK(dust_scene_resolve(&p, err, sizeof err) == DUST_EINVAL);
}

int main(void)
{
    RUN(collision_head_on);
    RUN(collision_oblique_and_gaps);
    RUN(collision_projectile_differs);
    RUN(collision_refusals);
    RUN(pair_setup);
    RUN(scene_defaults_and_resolve);
    RUN(scene_refusals);
    return test_summary();
}
