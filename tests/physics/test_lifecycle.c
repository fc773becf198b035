/*
 * test_lifecycle.c -- contact creation, breaking and recreation
 * (docs/model.md §3 hysteresis, §4, §12, §13.12).
 *
 * Proves, through the engine:
 *   - an approaching pair feels no force (and stores no energy) before
 *     d < r_i + r_j, and the contact is created at the first step with
 *     d < r_i + r_j;
 *   - energy sums run over registered contacts only: a pair inside the
 *     hysteresis band (r_i + r_j < d < r_i + r_j + delta_c) without a contact
 *     stores nothing and feels nothing, the same geometry with a contact
 *     stores U_N(delta) and is attracted;
 *   - a contact whose rolling, sliding and twisting springs are strained
 *     (elastically) and which is then pulled to delta = -1.05 delta_c is
 *     deleted at the first step beyond -delta_c, and E_break books exactly
 *     U_N(-delta_c) + U_s + U_r + U_t (U_N(-delta_c) = 4/45 F_c delta_c);
 *   - a deleted contact recreated later starts unstrained (n_i = -n_c,
 *     n_j = +n_c) with phi_t = 0;
 *   - just short of breaking (-0.999 delta_c) a contact survives and pulls
 *     with F_N(-0.999 delta_c); one step to -1.001 delta_c deletes it;
 *   - dust_sim_new refuses an initial contact stretched beyond -delta_c.
 */
#include <math.h>
#include <stdio.h>

#include "pair_util.h"
#include "testlib.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

TEST(no_force_before_touch)
{
    dust_pair_constants pc = pu_ice_pc();
    double h = 0.02, dt = h * pu_ice_tc(), v = 0.1;
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri + v * dt * 20.3, v, 0) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, h, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    int created_at = -1;
    for (int k = 1; k <= 30; k++) {
        CHECK(pu_step(s, 1) == 0);
        const double *x = dust_sim_positions(s), *F = dust_sim_forces(s), *M = dust_sim_torques(s);
        double d = x[3] - x[0];
        dust_counters c;
        dust_sim_counters(s, &c);
        if (d >= 2.0 * pc.ri) {
            CHECK(c.contacts == 0);
            for (int q = 0; q < 6; q++)
                CHECK(F[q] == 0.0 && M[q] == 0.0);
            dust_energy en;
            dust_sim_energy(s, &en);
            CHECK(en.u_normal == 0.0 && en.formed == 0.0);
        } else if (created_at < 0) {
            created_at = k;
            CHECK(c.contacts == 1 && c.created == 1);
            CHECK(F[0] > 0.0); /* attraction: particle 0 (left) pulled to +x */
        }
    }
    CHECK(created_at == 21);
    dust_sim_destroy(&s);
}

TEST(energy_over_registered_contacts_only)
{
    dust_pair_constants pc = pu_ice_pc();
    double d = 2.0 * pc.ri + 0.5 * pc.deltac;
    dust_effects e = pu_effects("none", 0.0);
    for (int with = 0; with <= 1; with++) {
        dust_system sys;
        CHECK(pu_pair_system(&sys, d, 0.0, with) == 0);
        dust_sim *s = NULL;
        CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
        dust_system_free(&sys);
        if (!s)
            return;
        dust_energy en;
        dust_sim_energy(s, &en);
        dust_counters c;
        dust_sim_counters(s, &c);
        const double *F = dust_sim_forces(s);
        if (!with) {
            CHECK(c.contacts == 0);
            CHECK(en.u_normal == 0.0 && en.total == 0.0);
            CHECK(F[0] == 0.0 && F[3] == 0.0);
            CHECK(pu_step(s, 50) == 0);
            dust_sim_counters(s, &c);
            CHECK(c.contacts == 0 && c.created == 0);
        } else {
            double q = pu_jkr_q(-0.5 * pc.deltac / pc.delta0);
            CHECK(c.contacts == 1);
            CHECK_CLOSE(en.u_normal, pc.fc * pc.deltac * pu_un_over_fcdc(q), 1e-12);
            CHECK_CLOSE(F[0], -pc.fc * pu_fn_over_fc(q), 1e-9); /* pulled towards +x */
            CHECK(en.formed == 0.0); /* initial contacts book no E_form */
        }
        dust_sim_destroy(&s);
    }
}

/* Drives the pair for n steps with the given velocities and spins. */
static int drive_n(dust_sim *s, int n, const double u0[3], const double u1[3], const double w0[3],
                   const double w1[3])
{
    for (int k = 0; k < n; k++) {
        pu_drive(s, 0, u0, w0);
        pu_drive(s, 1, u1, w1);
        if (pu_step(s, 1))
            return -1;
    }
    return 0;
}

TEST(strained_contact_breaks_and_recreates_unstrained)
{
    dust_pair_constants pc = pu_ice_pc();
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    const int n = 100;
    double dt = dust_sim_dt(s), z[3] = {0, 0, 0};
    /* rolling: gear mode about z, relative rotation 0.01 rad (|xi| = 5e-10 m) */
    double wr = 0.005 / (n * dt);
    double wr0[3] = {0, 0, wr}, wr1[3] = {0, 0, -wr};
    CHECK(drive_n(s, n, z, z, wr0, wr1) == 0);
    /* sliding: both turn by 1e-3 rad about y (|s| = 2e-10 m < s_crit) */
    double ws = 1e-3 / (n * dt);
    double ws0[3] = {0, ws, 0};
    CHECK(drive_n(s, n, z, z, ws0, ws0) == 0);
    /* twisting: +-0.004 rad about x (phi_t = 0.008 rad) */
    double wt = 0.004 / (n * dt);
    double wt0[3] = {wt, 0, 0}, wt1[3] = {-wt, 0, 0};
    CHECK(drive_n(s, n, z, z, wt0, wt1) == 0);
    dust_counters c;
    dust_sim_counters(s, &c);
    CHECK(c.inel_sliding == 0 && c.inel_rolling == 0 && c.inel_twisting == 0);
    dust_energy before;
    dust_sim_energy(s, &before);
    CHECK(before.u_sliding > 1e-19 && before.u_rolling > 1e-19 && before.u_twisting > 1e-19);
    /* pull apart along the axis, no spin: the tangential strain is frozen */
    const int np = 2000;
    double sep = (pc.delta0 + 1.05 * pc.deltac) / np / dt;
    double u0[3] = {-0.5 * sep, 0, 0}, u1[3] = {0.5 * sep, 0, 0};
    dust_energy last = before;
    int deleted_at = -1;
    double delta_del = NAN, delta_last = NAN;
    for (int k = 1; k <= np; k++) {
        CHECK(drive_n(s, 1, u0, u1, z, z) == 0);
        dust_sim_counters(s, &c);
        const double *x = dust_sim_positions(s);
        double delta = 2.0 * pc.ri - sqrt(pow(x[3] - x[0], 2) + pow(x[4] - x[1], 2) + pow(x[5] - x[2], 2));
        if (c.contacts == 1) {
            dust_sim_energy(s, &last);
            delta_last = delta;
        } else if (deleted_at < 0) {
            deleted_at = k;
            delta_del = delta;
        }
    }
    dust_energy after;
    dust_sim_energy(s, &after);
    double tang = last.u_sliding + last.u_rolling + last.u_twisting;
    printf("strained contact: U_s %.4e, U_r %.4e, U_t %.4e J at deletion (delta/delta_c = %.5f, last kept %.5f); "
           "E_break - tangential = %.9f F_c delta_c (expected 4/45 = 0.088888889)\n",
           last.u_sliding, last.u_rolling, last.u_twisting, delta_del / pc.deltac, delta_last / pc.deltac,
           (after.broken - tang) / (pc.fc * pc.deltac));
    CHECK(deleted_at > 0 && c.deleted == 1 && c.contacts == 0);
    CHECK(delta_del < -pc.deltac && delta_last >= -pc.deltac);
    CHECK_CLOSE(last.u_sliding, before.u_sliding, 1e-6);
    CHECK_CLOSE(last.u_rolling, before.u_rolling, 1e-6);
    CHECK_CLOSE(last.u_twisting, before.u_twisting, 1e-12);
    CHECK_CLOSE(after.broken, 4.0 / 45.0 * pc.fc * pc.deltac + tang, 1e-12);
    CHECK(after.u_normal == 0.0 && after.u_sliding == 0.0 && after.u_rolling == 0.0 && after.u_twisting == 0.0);
    /* push back together while spinning: the recreated contact is unstrained */
    double w0[3] = {3e6, -2e6, 1e6}, w1[3] = {-1e6, 4e6, 2e6};
    double back0[3] = {0.5 * sep, 0, 0}, back1[3] = {-0.5 * sep, 0, 0};
    int recreated = 0;
    for (int k = 0; k < 3 * np && !recreated; k++) {
        CHECK(drive_n(s, 1, back0, back1, w0, w1) == 0);
        dust_sim_counters(s, &c);
        if (c.contacts == 1) {
            recreated = 1;
            dust_contact_info ci;
            dust_sim_contact_info(s, 0, &ci);
            const double *x = dust_sim_positions(s);
            double dx[3] = {x[0] - x[3], x[1] - x[4], x[2] - x[5]}, dd = norm3(dx);
            double nc[3] = {dx[0] / dd, dx[1] / dd, dx[2] / dd};
            double e1[3] = {ci.ni[0] + nc[0], ci.ni[1] + nc[1], ci.ni[2] + nc[2]};
            double e2[3] = {ci.nj[0] - nc[0], ci.nj[1] - nc[1], ci.nj[2] - nc[2]};
            CHECK(norm3(e1) < 1e-15 && norm3(e2) < 1e-15);
            CHECK(ci.phi_t == 0.0);
            CHECK(ci.delta > 0.0);
            dust_energy en;
            dust_sim_energy(s, &en);
            CHECK(en.u_sliding < 1e-30 && en.u_rolling < 1e-30 && en.u_twisting == 0.0);
            CHECK(c.created == 1 && c.deleted == 1);
        }
    }
    CHECK(recreated);
    dust_sim_destroy(&s);
}

TEST(just_short_of_and_just_past_breaking)
{
    dust_pair_constants pc = pu_ice_pc();
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri + 0.999 * pc.deltac, 0.0, 1) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    double z[3] = {0, 0, 0}, dt = dust_sim_dt(s);
    CHECK(drive_n(s, 100, z, z, z, z) == 0); /* held at -0.999 delta_c */
    dust_counters c;
    dust_sim_counters(s, &c);
    CHECK(c.contacts == 1 && c.deleted == 0);
    dust_contact_info ci;
    dust_sim_contact_info(s, 0, &ci);
    CHECK_CLOSE(ci.delta, -0.999 * pc.deltac, 1e-9);
    /* the root is a near-double root here: compare with the force at the
     * engine's own delta */
    CHECK_CLOSE(-ci.force_i[0], pc.fc * pu_fn_over_fc(pu_jkr_q(ci.delta / pc.delta0)), 1e-7);
    CHECK(-ci.force_i[0] < -0.5 * pc.fc);
    /* one step: separation +0.002 delta_c, to -1.001 delta_c */
    double u = 0.002 * pc.deltac / dt;
    double u0[3] = {-0.5 * u, 0, 0}, u1[3] = {0.5 * u, 0, 0};
    CHECK(drive_n(s, 1, u0, u1, z, z) == 0);
    dust_sim_counters(s, &c);
    const double *x = dust_sim_positions(s);
    CHECK_CLOSE(2.0 * pc.ri - (x[3] - x[0]), -1.001 * pc.deltac, 1e-9);
    CHECK(c.contacts == 0 && c.deleted == 1);
    dust_energy en;
    dust_sim_energy(s, &en);
    CHECK_CLOSE(en.broken, 4.0 / 45.0 * pc.fc * pc.deltac, 1e-12);
    CHECK(dust_sim_forces(s)[0] == 0.0);
    dust_sim_destroy(&s);
    /* an initial contact beyond breaking is refused */
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri + 1.001 * pc.deltac, 0.0, 1) == 0);
    dust_sim_params p = {.effects = e, .time_step = 0.02, .threads = 1, .skin = 0.0};
    char err[256] = "";
    CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_EINVAL);
    CHECK(s == NULL);
    CHECK(err[0] != '\0');
    dust_system_free(&sys);
}

int main(void)
{
    RUN(no_force_before_touch);
    RUN(energy_over_registered_contacts_only);
    RUN(strained_contact_breaks_and_recreates_unstrained);
    RUN(just_short_of_and_just_past_breaking);
    return test_summary();
}
