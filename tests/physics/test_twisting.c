/*
 * test_twisting.c -- twisting past the critical angle under a kinematic
 * drive (docs/model.md §7, §8, §13.8).
 *
 * Opposite rotations +-psi of the two spheres about n_c, positions fixed, so
 * phi_t = 2 psi.  Proves, with the pure kernels (twisting_wada_*) and then
 * through the engine with prescribed spins:
 *   - the torque is k_t phi_t until |phi_t| = phi_t,crit = 0.019894 rad and
 *     then saturates at exactly M_t,crit = 2.8125e-16 N m, for both signs;
 *   - the dissipation from rest is k_t phi_t,crit (2 psi_total - phi_t,crit),
 *     within 1e-3 in the small-step limit; reversing from the saturated
 *     state first unloads elastically through 2 phi_t,crit;
 *   - the twist increment of the midpoint rule is dt (omega_i - omega_j).n_c.
 */
#include <math.h>
#include <stdio.h>

#include "effects/twisting_wada.h"
#include "pair_util.h"
#include "testlib.h"

/* Drives phi from phi0 by total in n equal steps; returns the dissipation. */
static double drive_kernel(const dust_pair_constants *pc, double *phi, double total, int n, double *max_err)
{
    const double nc[3] = {1.0 / 3.0, -2.0 / 3.0, 2.0 / 3.0};
    const double Mcrit = pc->kt * pc->phit_crit;
    double diss = 0.0;
    for (int k = 0; k < n; k++) {
        double before = twisting_wada_energy(pc->kt, *phi + total / n);
        *phi += total / n;
        double drop = twisting_wada_clip(pc->kt, pc->phit_crit, phi);
        double after = twisting_wada_energy(pc->kt, *phi);
        CHECK(drop >= 0.0);
        CHECK_NEAR(drop, before - after, 1e-12 * before);
        diss += drop;
        double mi[3] = {0, 0, 0}, mj[3] = {0, 0, 0};
        twisting_wada_torque(pc->kt, *phi, nc, mi, mj);
        double mn = sqrt(mi[0] * mi[0] + mi[1] * mi[1] + mi[2] * mi[2]);
        double dot = mi[0] * nc[0] + mi[1] * nc[1] + mi[2] * nc[2];
        CHECK_NEAR(dot, -pc->kt * *phi, 1e-15 * Mcrit); /* M_i = -k_t phi n_c */
        CHECK(mi[0] == -mj[0] && mi[1] == -mj[1] && mi[2] == -mj[2]);
        if (drop > 0.0 && fabs(mn - Mcrit) / Mcrit > *max_err)
            *max_err = fabs(mn - Mcrit) / Mcrit;
        CHECK(mn <= Mcrit * (1.0 + 1e-15));
    }
    return diss;
}

TEST(twisting_kernels)
{
    dust_pair_constants pc = pu_ice_pc();
    CHECK_CLOSE(pc.phit_crit, 0.019894, 3e-5);
    CHECK_CLOSE(pc.kt * pc.phit_crit, 2.8125e-16, 2e-5);
    const double psi_total = 0.05;
    const int N = 100000;
    for (int sign = -1; sign <= 1; sign += 2) {
        double phi = 0.0, err = 0.0;
        double diss = drive_kernel(&pc, &phi, sign * 2.0 * psi_total, N, &err);
        double diss_exp = pc.kt * pc.phit_crit * (2.0 * psi_total - pc.phit_crit);
        printf("twisting (kernels), sign %+d: phi_t = %.6f rad, dissipated %.6e J (expected %.6e), saturated "
               "torque error %.1e\n",
               sign, phi, diss, diss_exp, err);
        CHECK(phi == sign * pc.phit_crit);
        CHECK(err < 1e-15);
        CHECK_CLOSE(diss, diss_exp, 1e-3);
        /* reverse by 4 phi_crit: elastic through 2 phi_crit, then 2 phi_crit more */
        double d2 = drive_kernel(&pc, &phi, -sign * 4.0 * pc.phit_crit, N, &err);
        CHECK(phi == -sign * pc.phit_crit);
        CHECK_CLOSE(d2, pc.kt * pc.phit_crit * 2.0 * pc.phit_crit, 1e-3);
    }
    /* midpoint increment: n_c turning within the step */
    double wi[3] = {3.0, -1.0, 2.0}, wj[3] = {-1.0, 0.5, 0.0};
    double n0[3] = {1, 0, 0}, n1[3] = {0, 1, 0};
    double inc = twisting_wada_increment(0.1, wi, wj, n0, n1);
    CHECK_CLOSE(inc, 0.1 * (4.0 - 1.5) / sqrt(2.0), 1e-15);
}

static void twisting_engine(int sign)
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
    const int N = 10000;
    const double psi_total = 0.05, dt = dust_sim_dt(s);
    /* n_c = -e_x: sphere 0 turns by +psi about n_c, sphere 1 by -psi */
    double Om = sign * psi_total / (N * dt);
    double zero[3] = {0, 0, 0}, w0[3] = {-Om, 0, 0}, w1[3] = {Om, 0, 0};
    double Mcrit = pc.kt * pc.phit_crit, max_err = 0.0, m_last = NAN;
    int saturated = 0;
    for (int k = 0; k < N; k++) {
        pu_drive(s, 0, zero, w0);
        pu_drive(s, 1, zero, w1);
        if (pu_step(s, 1))
            break;
        dust_contact_info ci;
        dust_sim_contact_info(s, 0, &ci);
        double expect = 2.0 * sign * psi_total * (k + 1) / N;
        if (fabs(expect) <= pc.phit_crit * (1.0 - 1e-9))
            CHECK_CLOSE(ci.phi_t, expect, 1e-9);
        else {
            saturated = 1;
            CHECK(ci.phi_t == sign * pc.phit_crit);
            double mn = sqrt(ci.torque_i[0] * ci.torque_i[0] + ci.torque_i[1] * ci.torque_i[1] +
                             ci.torque_i[2] * ci.torque_i[2]);
            if (fabs(mn - Mcrit) / Mcrit > max_err)
                max_err = fabs(mn - Mcrit) / Mcrit;
            m_last = mn;
        }
    }
    dust_energy en;
    dust_sim_energy(s, &en);
    dust_counters c;
    dust_sim_counters(s, &c);
    double diss_exp = pc.kt * pc.phit_crit * (2.0 * psi_total - pc.phit_crit);
    printf("twisting (engine), sign %+d: %lld clips, dissipated %.6e J (expected %.6e), saturated torque %.6e N m "
           "(expected 2.8125e-16, max rel error %.1e)\n",
           sign, (long long)c.inel_twisting, en.inel_twisting, diss_exp, m_last, max_err);
    CHECK_CLOSE(m_last, 2.8125e-16, 2e-5);
    CHECK(saturated);
    CHECK(max_err < 1e-12);
    CHECK(c.inel_sliding == 0 && c.inel_rolling == 0);
    CHECK_CLOSE(en.inel_twisting, diss_exp, 1e-3);
    CHECK_CLOSE(en.u_twisting, 0.5 * pc.kt * pc.phit_crit * pc.phit_crit, 1e-12);
    dust_sim_destroy(&s);
}

TEST(twisting_engine_positive) { twisting_engine(+1); }
TEST(twisting_engine_negative) { twisting_engine(-1); }

int main(void)
{
    RUN(twisting_kernels);
    RUN(twisting_engine_positive);
    RUN(twisting_engine_negative);
    return test_summary();
}
