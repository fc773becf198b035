/*
 * test_diagnostics.c -- dust_sim_diagnostics (docs/diagnostics.md) on the
 * undamped head-on ice pair:
 *   - while apart: compression_length 0, separation = d, no contacts;
 *   - in contact: compression_length = 2 r - d (the pair's overlap), and its
 *     largest value matches the analytic maximum overlap of the JKR
 *     collision, U_N(delta_max) = mu v^2 / 2 + U_N(delta_form) (energy
 *     conservation, §12; delta_form ~ 0 for a touch early in the step),
 *     within 0.5 %;
 *   - the energies are dust_sim_energy's, bit for bit; the same sample on
 *     1 and 2 threads.
 */
#include <math.h>
#include <stdio.h>

#include "pair_util.h"
#include "testlib.h"

/* delta_max / delta_0 of an undamped head-on touch at relative speed v */
static double analytic_delta_max(double v, const dust_pair_constants *pc)
{
    const double q0 = pow(2.0 / 3.0, 2.0 / 3.0); /* delta = 0 */
    const double target = 0.5 * pc->mu * v * v / (pc->fc * pc->deltac) + pu_un_over_fcdc(q0);
    double lo = 1.0, hi = 1.0; /* U_N is smallest at q = 1, increasing beyond */
    while (pu_un_over_fcdc(hi) < target)
        hi *= 2.0;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi)
            break;
        if (pu_un_over_fcdc(mid) < target)
            lo = mid;
        else
            hi = mid;
    }
    const double q = 0.5 * (lo + hi);
    return 3.0 * q * q - 2.0 * sqrt(q);
}

static void run_pair(double v, int threads, double *max_comp, dust_diag *at_max)
{
    dust_material ice = dust_material_ice();
    const double h = 0.005, dt = h * dust_time_unit(&ice), r = ice.radius;
    const double gap = v * dt * (20 + 0.01);
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * r + gap, v, 0) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, h, threads) == DUST_OK);
    dust_system_free(&sys);
    *max_comp = 0.0;
    for (int n = 0; n < 200000 && s != NULL; n++) {
        dust_diag d;
        CHECK(dust_sim_diagnostics(s, 1, &d) == DUST_OK);
        const double *x = dust_sim_positions(s);
        const double dist = fabs(x[3] - x[0]);
        CHECK(d.n == 2 && d.step == n);
        CHECK_CLOSE(d.separation, dist, 1e-12);
        if (dist >= 2.0 * r) {
            CHECK(d.compression_length == 0.0);
        } else {
            CHECK_NEAR(d.compression_length, 2.0 * r - dist, 1e-12 * r);
            CHECK(d.contacts == 1 && d.contacts_between == 1 && d.coordination == 1.0);
        }
        dust_energy en;
        dust_sim_energy(s, &en);
        CHECK(memcmp(&en, &d.energy, sizeof en) == 0);
        if (d.compression_length > *max_comp) {
            *max_comp = d.compression_length;
            *at_max = d;
        } else if (*max_comp > 0.0 && d.compression_length < 0.5 * *max_comp) {
            break; /* past the turnaround */
        }
        if (pu_step(s, 1) != 0)
            break;
    }
    dust_sim_destroy(&s);
}

TEST(headon_max_compression)
{
    dust_pair_constants pc = pu_ice_pc();
    const double speeds[] = {1.0, 3.0};
    for (int i = 0; i < 2; i++) {
        double m1 = 0.0, m2 = 0.0;
        dust_diag d1, d2;
        run_pair(speeds[i], 1, &m1, &d1);
        run_pair(speeds[i], 2, &m2, &d2);
        const double expect = analytic_delta_max(speeds[i], &pc) * pc.delta0;
        printf("v = %g m/s: largest compression_length %.6e m, analytic delta_max %.6e m (%+.4f%%)\n", speeds[i], m1,
               expect, 100.0 * (m1 / expect - 1.0));
        CHECK(m1 > 0.0);
        CHECK_CLOSE(m1, expect, 5e-3);
        CHECK(memcmp(&d1, &d2, sizeof d1) == 0); /* any thread count */
    }
}

TEST(refuses_bad_split)
{
    dust_system sys;
    CHECK(pu_pair_system(&sys, 3e-7, 1.0, 0) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.01, 1) == DUST_OK);
    dust_system_free(&sys);
    dust_diag d;
    CHECK(dust_sim_diagnostics(s, 3, &d) == DUST_EINVAL);
    CHECK(dust_sim_diagnostics(s, 2, &d) == DUST_OK); /* no projectile: NaN */
    CHECK(isnan(d.separation) && isnan(d.compression_length));
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(headon_max_compression);
    RUN(refuses_bad_split);
    return test_summary();
}
