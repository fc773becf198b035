/*
 * test_chatter.c -- a contact created and broken over and over (issue 5
 * item 4; docs/model.md §3 hysteresis, §8, §12, §13.12).
 *
 * Two ice spheres, kinematically driven (pair_util.h pu_drive: particle 0
 * held, particle 1 moved so that the overlap follows
 *     delta(t) = -0.475 delta_c + 0.575 delta_c sin(2 pi t / T),
 * between +0.1 delta_c and -1.05 delta_c): in every period the pair touches
 * (a contact is created at delta > 0) and is pulled past -delta_c (the
 * contact is deleted), and each period starts and ends with the pair apart
 * and nothing stored.  The work the contact does on the particles over a
 * step is the trapezoid (1/2)(F_n + F_{n+1}) . dx + (1/2)(M_n + M_{n+1}) .
 * omega dt, the impulse-weighted work of velocity Verlet.  Invariants, per
 * period:
 *   - exactly one creation and one deletion (no spurious double events at
 *     the thresholds);
 *   - no energy gained from chattering: the contact's work over a period is
 *     negative (energy flows only from the driver into the hysteresis);
 *   - without spin it is the hysteresis loss of §3, -(U_N(-delta_c) -
 *     U_N(0)) = -0.935503 F_c delta_c, within (13/9) F_c u_max dt +
 *     1e-3 F_c delta_c: creation and deletion are each detected up to one
 *     step late, misbooking at most (8/9) F_c and (5/9) F_c times the step's
 *     travel u_max dt (§10); 1e-3 covers the trapezoid error of the smooth
 *     part;
 *   - the engine's ledger agrees: the work plus the period's increase of
 *     E_form + E_break + E_inel (§12) vanishes within the same tolerance,
 *     plus, with spin, the overshoot of the §8 booking, at most
 *     n_corrections * (1/2) k (travel per step)^2 (k_s with r W dt for
 *     sliding, k_r with R W dt for rolling; core_bugs.md), and the late
 *     detection of each deletion for the tangential springs: E_break books
 *     U_s + U_r of the step's rotated pointers, at most (k_s s_crit r +
 *     k_r xi_crit R) W dt more than at the true break.
 * Cases: slow (T = 40 t_c, h = 0.02), fast chatter (T = 2 t_c, h = 0.1:
 * 20 steps per period), and spinning (particle 1 turning at W = 0.01 rad/t_c
 * about z, so that sliding and rolling pass their limits in each contact);
 * each with both creation schemes.
 */
#include <math.h>
#include <stdio.h>

#include "pair_util.h"
#include "testlib.h"

#define HYSTERESIS 0.935503 /* U_N(-delta_c) - U_N(0), F_c delta_c (§3) */

static double booked(const dust_sim *s)
{
    dust_energy e;
    dust_sim_energy(s, &e);
    return e.formed + e.broken + e.inel_sliding + e.inel_rolling + e.inel_twisting;
}

static void chatter(double period_tc, double h, double spin_per_tc, int periods, dust_creation cr)
{
    dust_pair_constants pc = pu_ice_pc();
    double tc = pu_ice_tc(), dt = h * tc, T = period_tc * tc, W = spin_per_tc / tc;
    double mid = -0.475 * pc.deltac, amp = 0.575 * pc.deltac, sumr = pc.ri + pc.rj;
    dust_system sys;
    CHECK(pu_pair_system(&sys, sumr - mid, 0.0, 0) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = e;
    p.time_step = h;
    p.threads = 1;
    p.creation = cr;
    dust_sim *s = NULL;
    char err[256] = "";
    CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    int steps_per = (int)floor(period_tc / h + 0.5);
    double umax = amp * 2.0 * PU_PI / T;
    double tol = (13.0 / 9.0) * pc.fc * umax * dt + 1e-3 * pc.fc * pc.deltac;
    const double zero[3] = {0, 0, 0}, wv[3] = {0, 0, W};
    double fmin_w = INFINITY, fmax_w = -INFINITY, max_dev = 0.0, max_ledger = 0.0, max_ledger_tol = 0.0;
    int bad_events = 0;
    int64_t step = 0;
    for (int k = 0; k < periods; k++) {
        dust_counters c0;
        dust_sim_counters(s, &c0);
        double b0 = booked(s), work = 0.0;
        for (int n = 0; n < steps_per; n++, step++) {
            const double *x = dust_sim_positions(s);
            double target = x[0] + sumr - (mid + amp * sin(2.0 * PU_PI * (double)(step + 1) * dt / T));
            double u[3] = {(target - x[3]) / dt, 0.0, 0.0};
            double f0[3], m0[3];
            memcpy(f0, &dust_sim_forces(s)[3], sizeof f0);
            memcpy(m0, &dust_sim_torques(s)[3], sizeof m0);
            pu_drive(s, 0, zero, zero);
            pu_drive(s, 1, u, spin_per_tc != 0.0 ? wv : zero);
            if (pu_step(s, 1)) {
                dust_sim_destroy(&s);
                CHECK(0);
                return;
            }
            const double *f1 = &dust_sim_forces(s)[3], *m1 = &dust_sim_torques(s)[3];
            for (int a = 0; a < 3; a++)
                work += 0.5 * (f0[a] + f1[a]) * u[a] * dt + 0.5 * (m0[a] + m1[a]) * (a == 2 ? W : 0.0) * dt;
        }
        dust_counters c1;
        dust_sim_counters(s, &c1);
        if (c1.created - c0.created != 1 || c1.deleted - c0.deleted != 1 || c1.contacts != 0)
            bad_events++;
        double wn = work / (pc.fc * pc.deltac);
        fmin_w = fmin(fmin_w, wn);
        fmax_w = fmax(fmax_w, wn);
        if (spin_per_tc == 0.0)
            max_dev = fmax(max_dev, fabs(work + HYSTERESIS * pc.fc * pc.deltac));
        /* ledger: work + booked increase = 0, up to the event errors and the §8 overshoot */
        double travel = fabs(W) * dt;
        double over = (double)(c1.inel_sliding - c0.inel_sliding) * 0.5 * pc.ks * pow(pc.ri * travel, 2.0) +
                      (double)(c1.inel_rolling - c0.inel_rolling) * 0.5 * pc.kr * pow(pc.R * travel, 2.0) +
                      (double)(c1.deleted - c0.deleted) *
                          (pc.ks * pc.s_crit * pc.rj + pc.kr * pc.xi_crit * pc.R) * travel;
        double ledger = fabs(work + booked(s) - b0);

        max_ledger = fmax(max_ledger, ledger / (tol + over));
        max_ledger_tol = fmax(max_ledger_tol, (tol + over) / (pc.fc * pc.deltac));
    }
    dust_counters c;
    dust_sim_counters(s, &c);
    printf("T = %g t_c, h = %g, spin %g rad/t_c, %s: %d periods, %lld created, %lld deleted, %lld sliding / %lld "
           "rolling corrections; contact work per period in [%.4f, %.4f] F_c delta_c",
           period_tc, h, spin_per_tc, cr == DUST_CREATION_SUBSTEP ? "substep" : "boundary", periods,
           (long long)c.created, (long long)c.deleted, (long long)c.inel_sliding, (long long)c.inel_rolling, fmin_w,
           fmax_w);
    if (spin_per_tc == 0.0)
        printf(" (expected -%.6f within %.4f)", HYSTERESIS, tol / (pc.fc * pc.deltac));
    printf("; ledger residual at most %.3f of its tolerance (%.4f F_c delta_c)\n", max_ledger, max_ledger_tol);
    CHECK(bad_events == 0);
    CHECK(fmax_w < 0.0);
    if (spin_per_tc == 0.0)
        CHECK(max_dev <= tol);
    CHECK(max_ledger <= 1.0);
    if (spin_per_tc != 0.0)
        CHECK(c.inel_sliding > 0 && c.inel_rolling > 0); /* the case does load the tangential springs */
    dust_sim_destroy(&s);
}

TEST(slow_cycles)
{
    chatter(40.0, 0.02, 0.0, 10, DUST_CREATION_BOUNDARY);
    chatter(40.0, 0.02, 0.0, 10, DUST_CREATION_SUBSTEP);
}

TEST(fast_chatter)
{
    chatter(2.0, 0.1, 0.0, 50, DUST_CREATION_BOUNDARY);
    chatter(2.0, 0.1, 0.0, 50, DUST_CREATION_SUBSTEP);
}

TEST(spinning_cycles)
{
    chatter(20.0, 0.02, 0.01, 10, DUST_CREATION_BOUNDARY);
    chatter(20.0, 0.02, 0.01, 10, DUST_CREATION_SUBSTEP);
}

int main(void)
{
    RUN(slow_cycles);
    RUN(fast_chatter);
    RUN(spinning_cycles);
    return test_summary();
}
