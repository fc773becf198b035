/*
 * test_damped_threshold.c -- head-on sticking thresholds with normal damping
 * (docs/model.md §9, §13.4).
 *
 * Proves, through the engine at h = 0.01 with the touch at mid-step
 * (p = 0.5), by bisection on the relative velocity:
 *   - the thresholds of the §9 table: viscous zeta = 0.01 / 0.02 / 0.05 / 0.1
 *     / 0.2 / 0.3 -> 6.548 / 7.143 / 8.968 / 12.244 / 20.24 / 31.12 m/s and
 *     viscoelastic T_vis = 1e-13 / 1e-12 / 3e-12 / 4.607e-12 s -> 6.351 /
 *     10.10 / 21.61 / 38.00 m/s, within 0.5% (1% for those above 15 m/s);
 *   - the damping ratio implied by viscoelastic damping at a = a0,
 *     zeta_eq = 6.859e10 s^-1 * T_vis, and 2 sqrt(mu k_n) = 2.1548e-8 kg/s;
 *   - with T_vis = 1.25e-11 s the pair still sticks at 200 m/s.
 */
#include <math.h>
#include <stdio.h>

#include "effects/damping_viscoelastic.h"
#include "pair_util.h"
#include "testlib.h"

typedef struct row {
    const char *damping;
    double coef, v_exp;
} row;

static void check_rows(const row *rows, int n)
{
    for (int i = 0; i < n; i++) {
        dust_effects e = pu_effects(rows[i].damping, rows[i].coef);
        double tol = rows[i].v_exp > 15.0 ? 1e-2 : 5e-3;
        double v = pu_threshold(0.01, 0.5, &e, 0.8 * rows[i].v_exp, 1.25 * rows[i].v_exp, 22);
        printf("%-12s %-9g threshold %.4f m/s (expected %.4g, %+.3f%%)\n", rows[i].damping, rows[i].coef, v,
               rows[i].v_exp, 100.0 * (v / rows[i].v_exp - 1.0));
        CHECK_CLOSE(v, rows[i].v_exp, tol);
    }
}

TEST(damping_coefficients)
{
    dust_pair_constants pc = pu_ice_pc();
    CHECK_CLOSE(2.0 * sqrt(pc.mu * pc.kn), 2.1548e-8, 3e-5);
    double c = damping_viscoelastic_coefficient(1.0, pc.nu_i, pc.nu_j, pc.estar);
    CHECK_CLOSE(c * pc.a0 / (2.0 * sqrt(pc.mu * pc.kn)), 6.859e10, 1e-4);
}

TEST(viscous_thresholds)
{
    const row rows[] = {{"viscous", 0.01, 6.548}, {"viscous", 0.02, 7.143}, {"viscous", 0.05, 8.968},
                        {"viscous", 0.1, 12.244}, {"viscous", 0.2, 20.24},  {"viscous", 0.3, 31.12}};
    check_rows(rows, (int)(sizeof rows / sizeof rows[0]));
}

TEST(viscoelastic_thresholds)
{
    const row rows[] = {{"viscoelastic", 1e-13, 6.351},
                        {"viscoelastic", 1e-12, 10.10},
                        {"viscoelastic", 3e-12, 21.61},
                        {"viscoelastic", 4.607e-12, 38.00}};
    check_rows(rows, (int)(sizeof rows / sizeof rows[0]));
}

TEST(strong_viscoelastic_sticks_at_200)
{
    dust_effects e = pu_effects("viscoelastic", 1.25e-11);
    pu_headon_result r = pu_headon(200.0, 0.01, 0.5, 10, &e, 400.0);
    CHECK(r.ok);
    CHECK(!r.bounced);
    printf("T_vis = 1.25e-11 s at 200 m/s: %s after %lld steps\n", r.bounced ? "bounced" : "stuck",
           (long long)r.steps);
}

int main(void)
{
    RUN(damping_coefficients);
    RUN(viscous_thresholds);
    RUN(viscoelastic_thresholds);
    RUN(strong_viscoelastic_sticks_at_200);
    return test_summary();
}
