/*
 * test_resting.c -- a resting aggregate for 1e6 steps (issue 5 item 4;
 * docs/model.md §3, §11, §12, §14).  Label long.
 *
 * An 86-particle CPE aggregate (R_agg = 6 r1, phi = 0.4, every bond at JKR
 * equilibrium) with small random velocities (0.2 m/s scale) and spins
 * (1.5e6 rad/s scale), its centre-of-mass velocity removed, full model, no
 * damping, 1e6 steps at h = 0.02 (2e4 t_c = 5.5 us, about 4500 periods of
 * the normal mode).  The thermal energy is E_kin(0) ~ 1e-17 J, below half
 * of E_break = 6.12e-17 J, the least energy that takes one bond from
 * equilibrium to breaking (§2), while every bond starts at the minimum of
 * U_N and the tangential springs at zero.  Invariants:
 *   - no spontaneous break-up: no contact is ever deleted and the contact
 *     graph stays one connected cluster (checked every 1e4 steps): breaking
 *     a bond would need more energy than the whole aggregate has;
 *   - bounded drift: without contact events velocity Verlet keeps E_tot
 *     (§12) within a bounded band, with no secular growth: over the whole
 *     run max |E_tot(t) - E_tot(0)| stays below 3 times the band of the first
 *     1e4 steps plus 1e-3 E_kin(0) (room for the few sliding/rolling
 *     corrections the thermal motion may cause, each overbooked by at most
 *     (1/2) k |ds|^2, core_bugs.md), and the mean over the last tenth differs
 *     from the mean over the first tenth by less than 1e-3 E_kin(0);
 *   - no energy from nowhere: E_kin(t) <= E_kin(0) + 1e-3 E_kin(0) (no
 *     contact is created, so nothing can be released);
 *   - momentum and angular momentum conserved over the million steps to
 *     1e-10 of their scales (round-off accumulates), and the centre of mass
 *     moves less than 1e-9 r1.
 */
#include <math.h>
#include <stdio.h>

#include "stab_util.h"
#include "testlib.h"

#define STEPS 1000000
#define CHECK_EVERY 10000

static void centre_of_mass(const dust_sim *s, double x[3])
{
    double m = 0.0;
    x[0] = x[1] = x[2] = 0.0;
    const double *p = dust_sim_positions(s);
    for (size_t i = 0; i < dust_sim_n(s); i++) {
        double mi = dust_sim_mass(s, i);
        m += mi;
        for (int c = 0; c < 3; c++)
            x[c] += mi * p[3 * i + c];
    }
    for (int c = 0; c < 3; c++)
        x[c] /= m;
}

TEST(resting_aggregate_million_steps)
{
    dust_pair_constants pc = pu_ice_pc();
    dust_system sys;
    CHECK(pu_cluster(&sys, 6.0, 13u, 0.2, 1.5e6) == 0);
    double vcm[3] = {0, 0, 0};
    for (size_t i = 0; i < sys.n; i++)
        for (int c = 0; c < 3; c++)
            vcm[c] += sys.v[3 * i + c] / (double)sys.n;
    for (size_t i = 0; i < sys.n; i++)
        for (int c = 0; c < 3; c++)
            sys.v[3 * i + c] -= vcm[c];
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    dust_energy e0, en;
    dust_sim_energy(s, &e0);
    double ekin0 = e0.kin_trans + e0.kin_rot;
    printf("86 particles, E_kin(0) = %.3e J = %.3f E_break\n", ekin0, ekin0 / (1.542585 * pc.fc * pc.deltac));
    CHECK(ekin0 < 0.5 * 1.542585 * pc.fc * pc.deltac);
    pu_mom m0 = pu_momentum(s);
    double x0[3], x1[3];
    centre_of_mass(s, x0);

    double band0 = 0.0, maxdev = 0.0, ekin_max = 0.0, first = 0.0, last = 0.0, p_err = 0.0, l_err = 0.0;
    int nfirst = 0, nlast = 0, one_cluster = 1, finite = 1;
    for (int64_t n = 100; n <= STEPS; n += 100) {
        if (pu_step(s, 100)) {
            finite = 0;
            break;
        }
        dust_sim_energy(s, &en);
        double dev = en.total - e0.total;
        maxdev = fmax(maxdev, fabs(dev));
        if (n <= CHECK_EVERY)
            band0 = fmax(band0, fabs(dev));
        if (n <= STEPS / 10) {
            first += dev;
            nfirst++;
        } else if (n > STEPS - STEPS / 10) {
            last += dev;
            nlast++;
        }
        ekin_max = fmax(ekin_max, en.kin_trans + en.kin_rot);
        finite &= isfinite(en.total);
        if (n % CHECK_EVERY == 0) {
            dust_fragments f;
            CHECK(dust_sim_fragments(s, &f) == DUST_OK);
            one_cluster &= f.n_fragments == 1;
            dust_fragments_free(&f);
            pu_mom m = pu_momentum(s);
            for (int c = 0; c < 3; c++) {
                p_err = fmax(p_err, fabs(m.P[c] - m0.P[c]) / m0.p_scale);
                l_err = fmax(l_err, fabs(m.L[c] - m0.L[c]) / m0.l_scale);
            }
        }
    }
    dust_counters c;
    dust_sim_counters(s, &c);
    centre_of_mass(s, x1);
    double dcm = sqrt(pow(x1[0] - x0[0], 2) + pow(x1[1] - x0[1], 2) + pow(x1[2] - x0[2], 2));
    double trend = (nfirst && nlast) ? last / nlast - first / nfirst : NAN;
    printf("%d steps: %lld created, %lld deleted, %lld sliding / %lld rolling / %lld twisting corrections; "
           "E_tot band in the first 1e4 steps %.2e, over the run %.2e E_kin(0); trend (last - first tenth) "
           "%+.2e E_kin(0); max E_kin %.4f E_kin(0); |dP| %.1e, |dL| %.1e; centre of mass moved %.1e r1\n",
           STEPS, (long long)c.created, (long long)c.deleted, (long long)c.inel_sliding, (long long)c.inel_rolling,
           (long long)c.inel_twisting, band0 / ekin0, maxdev / ekin0, trend / ekin0, ekin_max / ekin0, p_err, l_err,
           dcm / pc.ri);
    CHECK(finite);
    CHECK(c.deleted == 0);
    CHECK(one_cluster);
    CHECK(maxdev < 3.0 * band0 + 1e-3 * ekin0);
    CHECK(fabs(trend) < 1e-3 * ekin0);
    CHECK(ekin_max <= 1.001 * ekin0);
    CHECK(p_err < 1e-10);
    CHECK(l_err < 1e-10);
    CHECK(dcm < 1e-9 * pc.ri);
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(resting_aggregate_million_steps);
    return test_summary();
}
