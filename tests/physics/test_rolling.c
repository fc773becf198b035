/*
 * test_rolling.c -- rolling past the critical displacement under a
 * kinematic drive (docs/model.md §6, §8, §13.6b).
 *
 * Positions fixed, the two spheres counter-rotate (gear mode) about an axis
 * perpendicular to n_c, so the relative rotation theta grows in small steps
 * and sliding stays zero.  Proves, first with the pure kernels
 * (rolling_wada_*, inelastic_wada_correct), then through the engine with
 * prescribed spins:
 *   - the torque follows k_r R^2 sin(theta) (linear growth), then saturates at
 *     M_r,crit sqrt(1 - (xi_crit/r1)^2) = 1.50792e-16 N m;
 *   - after each correction |xi| = xi_crit to 1e-10;
 *   - a relative rotation of pi/2 from rest dissipates k_r xi_crit (pi R/2 -
 *     xi_crit) = E_roll - k_r xi_crit^2 = 2.3446e-16 J (within 1e-3 in the
 *     small-step limit) and leaves (1/2) k_r xi_crit^2 = 1.206e-18 J stored;
 *   - drive work = dissipation + stored, to round-off, and the drive work
 *     equals the integral of the torque over the rotation.
 */
#include <math.h>
#include <stdio.h>

#include "effects/inelastic_wada.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "pair_util.h"
#include "testlib.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

static double tangential_energy(const dust_pair_constants *pc, const double ni[3], const double nj[3],
                                const double nc[3], double d)
{
    double sv[3], b;
    sliding_wada_displacement(ni, nj, nc, pc->ri, pc->rj, d, sv, &b);
    return sliding_wada_energy(pc->ks, sv) + rolling_wada_energy(pc->kr, pc->R, ni, nj);
}

TEST(rolling_constants)
{
    dust_pair_constants pc = pu_ice_pc();
    double E_roll = 6.0 * PU_PI * PU_PI * pc.gamma * pc.R * pc.xi_crit;
    CHECK_CLOSE(E_roll, 2.36871e-16, 3e-6);
    CHECK_CLOSE(E_roll, pc.kr * pc.xi_crit * PU_PI * pc.R / 2.0, 1e-12);
    CHECK_CLOSE(E_roll / (pc.fc * pc.deltac), 5.968, 1e-4);
    double diss = pc.kr * pc.xi_crit * (PU_PI * pc.R / 2.0 - pc.xi_crit);
    CHECK_CLOSE(diss, 2.3446e-16, 3e-5);
    CHECK_CLOSE(diss, E_roll - pc.kr * pc.xi_crit * pc.xi_crit, 1e-12);
    CHECK_CLOSE(0.5 * pc.kr * pc.xi_crit * pc.xi_crit, 1.206e-18, 5e-4);
    double rr = pc.xi_crit / pc.ri;
    CHECK_CLOSE(pc.kr * pc.R * pc.xi_crit * sqrt(1.0 - rr * rr), 1.50792e-16, 4e-6);
}

TEST(rolling_drive_kernels)
{
    dust_pair_constants pc = pu_ice_pc();
    const double d = 2.0 * pc.ri - pc.delta0;
    const double nc[3] = {1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};
    const double axis[3] = {2.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0}; /* perpendicular to nc */
    const int N = 1000000;
    const double dth = 0.5 * PU_PI / N;
    double ni[3] = {-nc[0], -nc[1], -nc[2]}, nj[3] = {nc[0], nc[1], nc[2]};
    double Msat = pc.kr * pc.R * pc.xi_crit * sqrt(1.0 - pow(pc.xi_crit / pc.ri, 2.0));
    double W = 0.0, drive = 0.0, diss = 0.0, torque_work = 0.0;
    double max_lin_err = 0.0, max_xi_err = 0.0, max_sat_err = 0.0, max_s = 0.0;
    int first_clip = -1, clipped_steps = 0;
    double M0[3] = {0, 0, 0}, M0j[3] = {0, 0, 0};
    for (int k = 1; k <= N; k++) {
        /* torque before the rotation step (on sphere i, about the axis) */
        double Mi_a = M0[0] * axis[0] + M0[1] * axis[1] + M0[2] * axis[2];
        double a[3], b[3];
        pu_rotate(axis, 0.5 * dth, ni, a);
        pu_rotate(axis, -0.5 * dth, nj, b);
        for (int c = 0; c < 3; c++) {
            ni[c] = a[c];
            nj[c] = b[c];
        }
        double Wb = tangential_energy(&pc, ni, nj, nc, d);
        double Mb[3] = {0, 0, 0}, Mbj[3] = {0, 0, 0};
        rolling_wada_torque(pc.kr, pc.R, ni, nj, Mb, Mbj);
        double Mi_b = Mb[0] * axis[0] + Mb[1] * axis[1] + Mb[2] * axis[2];
        /* the drive turns i by +dth/2 and j by -dth/2 against M_i, M_j = -M_i */
        torque_work += -0.5 * (Mi_a + Mi_b) * dth;
        drive += Wb - W;
        int mask = inelastic_wada_correct(ni, nj, nc, pc.ri, pc.rj, pc.s_crit, pc.xi_crit);
        CHECK(!(mask & INELASTIC_SLIDING));
        double Wa = tangential_energy(&pc, ni, nj, nc, d);
        CHECK(Wb - Wa >= 0.0);
        diss += Wb - Wa;
        W = Wa;
        for (int c = 0; c < 3; c++)
            M0[c] = M0j[c] = 0.0;
        rolling_wada_torque(pc.kr, pc.R, ni, nj, M0, M0j);
        double xi[3] = {pc.R * (ni[0] + nj[0]), pc.R * (ni[1] + nj[1]), pc.R * (ni[2] + nj[2])};
        double sv[3], bb;
        sliding_wada_displacement(ni, nj, nc, pc.ri, pc.rj, d, sv, &bb);
        if (norm3(sv) > max_s)
            max_s = norm3(sv);
        double Mn = norm3(M0);
        if (mask & INELASTIC_ROLLING) {
            if (first_clip < 0)
                first_clip = k;
            clipped_steps++;
            double e1 = fabs(norm3(xi) - pc.xi_crit) / pc.xi_crit;
            if (e1 > max_xi_err)
                max_xi_err = e1;
            double e2 = fabs(Mn - Msat) / Msat;
            if (e2 > max_sat_err)
                max_sat_err = e2;
        } else if (first_clip < 0) {
            /* elastic: |M| = k_r R^2 |n_i x n_j| = k_r R^2 sin(theta) */
            double e3 = fabs(Mn - pc.kr * pc.R * pc.R * sin(k * dth)) / (pc.kr * pc.R * pc.R * sin(k * dth));
            if (e3 > max_lin_err)
                max_lin_err = e3;
        }
        CHECK(Mn <= Msat * (1.0 + 1e-12));
    }
    double diss_exp = pc.kr * pc.xi_crit * (PU_PI * pc.R / 2.0 - pc.xi_crit);
    printf("rolling (kernels): saturation at theta = %.6e rad (expected xi_crit/R = %.6e), dissipated %.6e J "
           "(expected %.5e), stored %.6e J (expected %.4e), drive %.6e J, torque integral %.6e J\n",
           first_clip * dth, pc.xi_crit / pc.R, diss, diss_exp, W, 0.5 * pc.kr * pc.xi_crit * pc.xi_crit, drive,
           torque_work);
    printf("rolling (kernels): max |s| = %.3g m over the drive\n", max_s);
    CHECK(first_clip > 0 && clipped_steps > N / 2);
    CHECK_NEAR(first_clip * dth, asin(pc.xi_crit / pc.ri) * 2.0, 2.0 * dth);
    CHECK(max_lin_err < 1e-9);
    CHECK(max_xi_err < 1e-10);
    CHECK(max_sat_err < 1e-10);
    /* sliding stays zero up to the round-off of 1e6 rotations (~1e-16 r each,
     * a random walk: ~1e-20 m) */
    CHECK(max_s < 1e-10 * pc.s_crit);
    CHECK_CLOSE(diss, 2.3446e-16, 1e-3);
    CHECK_CLOSE(diss, diss_exp, 1e-3);
    CHECK_CLOSE(W, 0.5 * pc.kr * pc.xi_crit * pc.xi_crit, 1e-9);
    CHECK_CLOSE(drive, diss + W, 1e-12);
    CHECK_CLOSE(torque_work, drive, 1e-6);
}

TEST(rolling_drive_engine)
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
    const int N = 200000;
    double dt = dust_sim_dt(s);
    double Om = 0.5 * PU_PI / (2.0 * N * dt); /* relative rotation pi/2 in N steps */
    double zero[3] = {0, 0, 0}, w0[3] = {0, 0, Om}, w1[3] = {0, 0, -Om};
    double Msat = pc.kr * pc.R * pc.xi_crit * sqrt(1.0 - pow(pc.xi_crit / pc.ri, 2.0));
    double max_xi_err = 0.0, max_sat_err = 0.0;
    int64_t prev_inel = 0;
    for (int k = 0; k < N; k++) {
        pu_drive(s, 0, zero, w0);
        pu_drive(s, 1, zero, w1);
        if (pu_step(s, 1))
            break;
        dust_counters c;
        dust_sim_counters(s, &c);
        if (c.inel_rolling > prev_inel) {
            prev_inel = c.inel_rolling;
            dust_contact_info ci;
            dust_sim_contact_info(s, 0, &ci);
            double xi[3] = {pc.R * (ci.ni[0] + ci.nj[0]), pc.R * (ci.ni[1] + ci.nj[1]), pc.R * (ci.ni[2] + ci.nj[2])};
            double e1 = fabs(norm3(xi) - pc.xi_crit) / pc.xi_crit;
            if (e1 > max_xi_err)
                max_xi_err = e1;
            double e2 = fabs(norm3(ci.torque_i) - Msat) / Msat;
            if (e2 > max_sat_err)
                max_sat_err = e2;
        }
    }
    dust_energy en;
    dust_sim_energy(s, &en);
    dust_counters c;
    dust_sim_counters(s, &c);
    printf("rolling (engine): %lld corrections, dissipated %.6e J (expected 2.3446e-16), stored %.6e J "
           "(expected 1.206e-18), max ||xi| - xi_crit| = %.2e xi_crit, saturated torque error %.2e\n",
           (long long)c.inel_rolling, en.inel_rolling, en.u_rolling, max_xi_err, max_sat_err);
    CHECK(c.inel_rolling > N / 2);
    CHECK(c.inel_sliding == 0 && c.contacts == 1);
    CHECK(max_xi_err < 1e-10);
    CHECK(max_sat_err < 1e-9);
    CHECK_CLOSE(en.inel_rolling, 2.3446e-16, 1e-3);
    CHECK_CLOSE(en.u_rolling, 1.206e-18, 5e-4);
    CHECK(en.u_sliding < 1e-12 * en.u_rolling);
    CHECK(en.inel_sliding == 0.0);
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(rolling_constants);
    RUN(rolling_drive_kernels);
    RUN(rolling_drive_engine);
    return test_summary();
}
