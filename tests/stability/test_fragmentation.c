/*
 * test_fragmentation.c -- aggregate collisions at 30-100 m/s, into the
 * fragmentation regime (issue 5 item 4; docs/model.md §3, §8, §10, §12, §15).
 *
 * Two CPE aggregates R_agg/r1 = 5 (50 particles each, phi = 0.4), head-on,
 * full model, no damping, to the end of the §16 stopping rule, at 30, 60 and
 * 100 m/s, each at h = 0.02 and h = 0.01, with both contact-creation schemes
 * at 100 m/s.  Invariants checked, all from stab_util.h su_watch except the
 * last two:
 *   - no non-finite position, velocity or spin at any sample (every 200
 *     steps) and no engine error;
 *   - total momentum and angular momentum conserved to round-off (1e-12 and
 *     1e-11 of their scales; the contact forces and torques are pairwise
 *     balanced, §5);
 *   - no energy from nowhere: E_kin(t) <= E_kin(0) + n_created * 0.607082 F_c
 *     delta_c (+ 1e-3 E_kin(0)), and no particle faster than
 *     sqrt(2 E_kin,bound / m);
 *   - the energy balance of §12 closes as dt -> 0.  Its drift D(h) =
 *     E_tot(end) - E_tot(0) has two first-order sources: creation and
 *     breaking detected at step boundaries (§10; each event misbooks up to
 *     (8/9 or 5/9) F_c u dt, u the approach speed, with a random sign), and
 *     the §8 booking of the exact potential drop, which includes the
 *     overshoot past the critical displacement accumulated during the step,
 *     (1/2) k |ds|^2 per correction, never paid by the motion (a systematic
 *     gain, 6-10 % of E_kin(0) at h = 0.02; reported in /work/core_bugs.md).
 *     So halving dt must halve D (D(h/2)/D(h) = 0.5 +- 0.1), and the
 *     extrapolation 2 D(h/2) - D(h), which removes the first-order part,
 *     must vanish within tol = 1e-3 E_kin(0) + 3 sqrt(n_events) (13/9) F_c
 *     v_col dt(h): the velocity-Verlet remainder plus three standard
 *     deviations of the random event errors, which do not cancel between two
 *     different trajectories;
 *   - at 100 m/s the aggregates fragment (N_lar < N_tar): the kinetic energy
 *     per particle, (1/2) m (v/2)^2 = 5.2e-15 J, is 30 times the energy of
 *     breaking all of a particle's bonds (about 2.7 bonds of E_break =
 *     6.12e-17 J each at the CPE coordination 5.4), so the test does exercise
 *     fragmentation.
 */
#include <math.h>
#include <stdio.h>

#include "stab_util.h"
#include "testlib.h"

typedef struct frag_case {
    double v;
    dust_creation cr;
} frag_case;

static void run_case(const frag_case *fc)
{
    dust_pair_constants pc = pu_ice_pc();
    const double hs[2] = {0.02, 0.01};
    double D[2] = {0, 0}, events = 0.0, ekin0 = 0.0;
    for (int k = 0; k < 2; k++) {
        dust_scene sc = su_collision_scene(5.0, fc->v, 0.0, 7u, hs[k]);
        su_watch_result w = su_watch(&sc, fc->cr, 200);
        CHECK(w.ok);
        if (!w.ok)
            return;
        D[k] = w.etot1 - w.etot0;
        ekin0 = w.ekin0;
        events += (double)(w.res.counters.created + w.res.counters.deleted);
        printf("v = %g m/s, %s, h = %g: %s (N_lar %zu of %zu, %zu fragments), %lld created, %lld deleted, "
               "%lld sliding corrections; fastest %.1f m/s (%.3f of the bound); |dP| %.1e, |dL| %.1e; "
               "D = %+.4f E_kin(0)\n",
               fc->v, fc->cr == DUST_CREATION_SUBSTEP ? "substep" : "boundary", hs[k],
               dust_outcome_name(w.res.outcome), w.res.n_largest, w.res.n_total, w.res.n_fragments,
               (long long)w.res.counters.created, (long long)w.res.counters.deleted,
               (long long)w.res.counters.inel_sliding, w.vmax, w.speed_ratio, w.p_err, w.l_err, D[k] / w.ekin0);
        CHECK(w.finite);
        CHECK(w.p_err < 1e-12);
        CHECK(w.l_err < 1e-11);
        CHECK(w.ekin_excess <= 0.0);
        CHECK(w.speed_ratio <= 1.0);
        if (fc->v >= 100.0)
            CHECK(w.res.n_largest < w.res.n_target);
        dust_result_free(&w.res);
    }
    double dt = hs[0] * pu_ice_tc();
    double tol = 1e-3 * ekin0 + 3.0 * sqrt(events) * (13.0 / 9.0) * pc.fc * fc->v * dt;
    double rich = 2.0 * D[1] - D[0];
    printf("  D(h/2)/D(h) = %.3f (expected 0.5 +- 0.1); 2 D(h/2) - D(h) = %+.2e E_kin(0) (tolerance %.2e)\n",
           D[1] / D[0], rich / ekin0, tol / ekin0);
    CHECK(fabs(D[1] / D[0] - 0.5) < 0.1);
    CHECK(fabs(rich) < tol);
}

TEST(collision_30_m_per_s)
{
    frag_case c = {30.0, DUST_CREATION_BOUNDARY};
    run_case(&c);
}

TEST(collision_60_m_per_s)
{
    frag_case c = {60.0, DUST_CREATION_SUBSTEP};
    run_case(&c);
}

TEST(collision_100_m_per_s_both_schemes)
{
    frag_case c = {100.0, DUST_CREATION_BOUNDARY};
    run_case(&c);
    c.cr = DUST_CREATION_SUBSTEP;
    run_case(&c);
}

int main(void)
{
    RUN(collision_30_m_per_s);
    RUN(collision_60_m_per_s);
    RUN(collision_100_m_per_s_both_schemes);
    return test_summary();
}
