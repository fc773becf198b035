/*
 * test_headon.c -- the undamped head-on pair (docs/model.md §3,
 * §10, §13.3).
 *
 * Proves, through the engine, with the touching phase p fixed by the initial
 * gap v dt (k + p):
 *   - the sticking threshold v_s = sqrt(4 * 0.935503 F_c delta_c/m) = 5.9545
 *     m/s within 0.05% for p = 0.5 at h = 0.1, 0.05, 0.01;
 *   - the first-order phase error: +0.92% +- 0.1% for p = 0.001 at h = 0.02
 *     (§10 table), and halving h halves it (+0.46%);
 *   - restitution e(v) = sqrt(1 - (v_s/v)^2): e(8) = 0.6678 and
 *     e(10) = 0.8034 within 0.01 at h = 0.01 for any phase; e(6.5) = 0.4010
 *     within 0.01 at p = 0.5 (there the threshold error is 0.05%, which moves
 *     e by 0.001; at the worst phase it moves e by 0.013, so §13.3 states the
 *     any-phase tolerance only for v >= 8 m/s);
 *   - below threshold the pair stays bound and keeps oscillating with a
 *     steady amplitude (no loss without damping);
 *   - break-point regression: the threshold is far from 4.18 m/s, the value a
 *     contact breaking at the force minimum would give, and 5 m/s sticks.
 */
#include <math.h>
#include <stdio.h>

#include "pair_util.h"
#include "testlib.h"

#define V_STICK 5.9545

TEST(threshold_midstep)
{
    dust_effects e = pu_effects("none", 0.0);
    const double hs[] = {0.1, 0.05, 0.01};
    for (int i = 0; i < 3; i++) {
        double v = pu_threshold(hs[i], 0.5, &e, 4.0, 8.0, 25);
        printf("threshold h = %g, p = 0.5: %.5f m/s (expected %.4f, %+.4f%%)\n", hs[i], v, V_STICK,
               100.0 * (v / V_STICK - 1.0));
        CHECK_CLOSE(v, V_STICK, 5e-4);
    }
}

TEST(threshold_phase_error_first_order)
{
    dust_effects e = pu_effects("none", 0.0);
    double v2 = pu_threshold(0.02, 0.001, &e, 4.0, 8.0, 25);
    double v1 = pu_threshold(0.01, 0.001, &e, 4.0, 8.0, 25);
    double x2 = 100.0 * (v2 / V_STICK - 1.0), x1 = 100.0 * (v1 / V_STICK - 1.0);
    printf("threshold p = 0.001: h = 0.02 %.5f m/s (%+.3f%%, expected +0.92%%), h = 0.01 %.5f m/s (%+.3f%%, "
           "expected +0.46%%), ratio %.3f\n",
           v2, x2, v1, x1, x1 / x2);
    CHECK_NEAR(x2, 0.92, 0.1);
    CHECK_NEAR(x1, 0.46, 0.05);
    CHECK_NEAR(x1 / x2, 0.5, 0.05);
}

TEST(restitution)
{
    dust_effects e = pu_effects("none", 0.0);
    const double phases[] = {0.001, 0.25, 0.5, 0.75, 0.999};
    const double v[] = {8.0, 10.0}, e_exp[] = {0.6678, 0.8034};
    for (int i = 0; i < 2; i++) {
        CHECK_CLOSE(sqrt(1.0 - (V_STICK / v[i]) * (V_STICK / v[i])), e_exp[i], 2e-4);
        for (int k = 0; k < 5; k++) {
            pu_headon_result r = pu_headon(v[i], 0.01, phases[k], 10, &e, 400.0);
            CHECK(r.ok && r.bounced);
            printf("e(%g m/s), p = %g: %.4f (expected %.4f)\n", v[i], phases[k], r.e, e_exp[i]);
            CHECK_NEAR(r.e, e_exp[i], 0.01);
        }
    }
    pu_headon_result r = pu_headon(6.5, 0.01, 0.5, 10, &e, 400.0);
    CHECK(r.ok && r.bounced);
    printf("e(6.5 m/s), p = 0.5: %.4f (expected 0.4010)\n", r.e);
    CHECK_NEAR(r.e, 0.4010, 0.01);
}

/* Below threshold: bound for 1e5 steps (1000 t_c, about 200 oscillations of
 * the compressed pair), the amplitude unchanged. */
TEST(below_threshold_stays_bound)
{
    dust_pair_constants pc = pu_ice_pc();
    double h = 0.01, v = 5.5, dt = h * pu_ice_tc();
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri + v * dt * 10.5, v, 0) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, h, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    double prev_vr = -v, first_max = NAN, max_delta = -1.0, dev = 0.0, min_delta = 1.0;
    int turns = 0;
    dust_energy e0, e1, ef;
    double etot_dev = 0.0, ekin0 = 0.0, jump = NAN;
    int formed = 0;
    for (int n = 0; n < 100000; n++) {
        CHECK(pu_step(s, 1) == 0);
        const double *x = dust_sim_positions(s), *vel = dust_sim_velocities(s);
        double delta = 2.0 * pc.ri - (x[3] - x[0]), vr = vel[3] - vel[0];
        if (n == 0) {
            dust_sim_energy(s, &e0);
            ekin0 = e0.kin_trans;
        }
        if (!formed && delta > 0.0) {
            /* the creation step: E_form = -U_N(delta_form) makes E_tot jump
             * by U_N(0) - U_N(delta_form) ~ (8/9) F_c p v dt (first order in
             * dt, §10); after it there are no events */
            formed = 1;
            dust_sim_energy(s, &ef);
            jump = ef.total - e0.total;
            e0 = ef;
        }
        if (delta > max_delta)
            max_delta = delta;
        if (delta < min_delta && turns > 0)
            min_delta = delta;
        if (prev_vr < 0.0 && vr >= 0.0) { /* end of a compression */
            turns++;
            if (isnan(first_max))
                first_max = max_delta;
            else if (fabs(max_delta - first_max) / first_max > dev)
                dev = fabs(max_delta - first_max) / first_max;
            max_delta = -1.0;
        }
        prev_vr = vr;
        if (formed && n % 97 == 0) {
            dust_sim_energy(s, &e1);
            if (fabs(e1.total - e0.total) > etot_dev)
                etot_dev = fabs(e1.total - e0.total);
        }
    }
    dust_counters c;
    dust_sim_counters(s, &c);
    printf("v = 5.5 m/s: %d compressions in 1000 t_c, amplitude spread %.2e, deepest stretch %.4f delta_c, "
           "E_tot jump at formation %.3e J (bound (8/9) F_c v dt = %.3e J), then |dE_tot| max %.2e E_kin(0)\n",
           turns, dev, min_delta / pc.deltac, jump, 8.0 / 9.0 * pc.fc * v * dt, etot_dev / ekin0);
    CHECK(c.created == 1 && c.deleted == 0 && c.contacts == 1);
    CHECK(turns > 100);
    CHECK(dev < 1e-3);
    CHECK(min_delta > -pc.deltac);
    CHECK(fabs(jump) < 8.0 / 9.0 * pc.fc * v * dt);
    CHECK(etot_dev < 1e-4 * ekin0);
    dust_sim_destroy(&s);
}

/* A contact deleted at the force minimum (-0.48075 delta_c) would lose only
 * 0.462014 F_c delta_c per cycle: threshold 4.18 m/s. */
TEST(break_point_regression)
{
    dust_effects e = pu_effects("none", 0.0);
    CHECK_CLOSE(sqrt(4.0 * 0.462014 * 3.96900e-17 / 4.18879e-18), 4.18, 2e-3);
    pu_headon_result r = pu_headon(5.0, 0.01, 0.5, 10, &e, 400.0);
    CHECK(r.ok && !r.bounced);
    r = pu_headon(4.4, 0.01, 0.5, 10, &e, 400.0);
    CHECK(r.ok && !r.bounced);
    double v = pu_threshold(0.01, 0.5, &e, 3.0, 8.0, 20);
    CHECK(fabs(v - 4.18) > 1.0);
    CHECK_CLOSE(v, V_STICK, 5e-4);
}

int main(void)
{
    RUN(threshold_midstep);
    RUN(threshold_phase_error_first_order);
    RUN(restitution);
    RUN(below_threshold_stays_bound);
    RUN(break_point_regression);
    return test_summary();
}
