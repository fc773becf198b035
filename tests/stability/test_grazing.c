/*
 * test_grazing.c -- grazing collisions at large impact parameter (issue 5
 * item 4; docs/model.md §5-8, §12, §15).
 *
 * Two CPE aggregates R_agg/r1 = 5, full model, no damping, offset by
 * b = 9 r1 and 9.6 r1 (0.9 and 0.96 of the touching distance 2 R_agg): a few
 * monomers of the rims meet at an angle, slide and roll over each other, and
 * the contact is sheared and spun up rather than compressed.  At 10 and
 * 30 m/s, h = 0.02 and 0.01.  Invariants:
 *   - finite state, no engine error;
 *   - angular momentum sum (m x x v + I omega) about the origin conserved to
 *     round-off (1e-11 of its scale): the orbital angular momentum of the
 *     offset approach is large and flows into spins through the sliding,
 *     rolling and twisting torques, which balance only if every lever arm is
 *     right (M_i + M_j + (x_i - x_j) x F_i = 0, §5); momentum to 1e-12;
 *   - no energy from nowhere (E_kin bound and per-particle speed bound of
 *     stab_util.h);
 *   - at least one contact between the aggregates was created (the test
 *     exercises a touch, not a miss);
 *   - the energy balance closes as dt -> 0, as in test_fragmentation.c:
 *     D(h/2)/D(h) = 0.5 +- 0.1 when D(h) is above the event noise, and
 *     |2 D(h/2) - D(h)| < 1e-3 E_kin(0) + 3 sqrt(n_events) (13/9) F_c v dt.
 */
#include <math.h>
#include <stdio.h>

#include "stab_util.h"
#include "testlib.h"

static void run_case(double b_over_r1, double v)
{
    dust_pair_constants pc = pu_ice_pc();
    const double hs[2] = {0.02, 0.01};
    double D[2] = {0, 0}, events = 0.0, ekin0 = 0.0;
    for (int k = 0; k < 2; k++) {
        dust_scene sc = su_collision_scene(5.0, v, b_over_r1, 3u, hs[k]);
        su_watch_result w = su_watch(&sc, DUST_CREATION_BOUNDARY, 200);
        CHECK(w.ok);
        if (!w.ok)
            return;
        D[k] = w.etot1 - w.etot0;
        ekin0 = w.ekin0;
        events += (double)(w.res.counters.created + w.res.counters.deleted);
        printf("b = %g r1, v = %g m/s, h = %g: %s (N_lar %zu, %zu fragments), %lld created, %lld deleted, "
               "%lld rolling corrections; |dP| %.1e, |dL| %.1e; fastest %.3f of the bound; D = %+.4f E_kin(0)\n",
               b_over_r1, v, hs[k], dust_outcome_name(w.res.outcome), w.res.n_largest, w.res.n_fragments,
               (long long)w.res.counters.created, (long long)w.res.counters.deleted,
               (long long)w.res.counters.inel_rolling, w.p_err, w.l_err, w.speed_ratio, D[k] / w.ekin0);
        CHECK(w.finite);
        CHECK(w.p_err < 1e-12);
        CHECK(w.l_err < 1e-11);
        CHECK(w.ekin_excess <= 0.0);
        CHECK(w.speed_ratio <= 1.0);
        CHECK(w.res.counters.created >= 1);
        dust_result_free(&w.res);
    }
    double dt = hs[0] * pu_ice_tc();
    double noise = 1e-3 * ekin0 + 3.0 * sqrt(events) * (13.0 / 9.0) * pc.fc * v * dt;
    double rich = 2.0 * D[1] - D[0];
    printf("  D(h/2)/D(h) = %.3f; 2 D(h/2) - D(h) = %+.2e E_kin(0) (tolerance %.2e)\n", D[1] / D[0], rich / ekin0,
           noise / ekin0);
    if (fabs(D[0]) > 5.0 * noise)
        CHECK(fabs(D[1] / D[0] - 0.5) < 0.1);
    CHECK(fabs(rich) < noise);
}

TEST(grazing_b9_10_m_per_s)
{
    run_case(9.0, 10.0);
}

TEST(grazing_b9_30_m_per_s)
{
    run_case(9.0, 30.0);
}

TEST(grazing_b9p6_30_m_per_s)
{
    run_case(9.6, 30.0);
}

int main(void)
{
    RUN(grazing_b9_10_m_per_s);
    RUN(grazing_b9_30_m_per_s);
    RUN(grazing_b9p6_30_m_per_s);
    return test_summary();
}
