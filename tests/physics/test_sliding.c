/*
 * test_sliding.c -- sliding past the critical displacement: sphere i orbits
 * sphere j at fixed d = 2 r1 - delta_0 by an angle alpha, without spin
 * (docs/model.md §5, §8, §13.7).
 *
 * Proves, first with the pure kernels (sliding_wada_*, inelastic_wada_correct)
 * in small steps of alpha, then through the engine with the orbit imposed as
 * a kinematic drive:
 *   - before saturation |s| = (r_i + r_j) sin(alpha) and xi = 0;
 *   - the force is b k_s |s| with b = (r_i + r_j - s0.n_c)/d, where
 *     s0.n_c = (r_i + r_j)(1 - cos(alpha));
 *   - saturation at alpha = 2.1535e-3 rad with force 3.42762e-8 N
 *     (b = 1.005128), within 1e-5;
 *   - xi stays 0 to round-off after the corrections;
 *   - the dissipation is k_s s_crit ((r_i + r_j) alpha_total - s_crit),
 *     within 1e-3 in the small-step limit.
 */
#include <math.h>
#include <stdio.h>

#include "effects/inelastic_wada.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "pair_util.h"
#include "testlib.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

#define ALPHA_TOTAL 0.05

TEST(sliding_orbit_kernels)
{
    dust_pair_constants pc = pu_ice_pc();
    const double d = 2.0 * pc.ri - pc.delta0, sum = pc.ri + pc.rj;
    CHECK_CLOSE(sum / d, 1.005128, 1e-6);
    const double nc0[3] = {2.0 / 3.0, -2.0 / 3.0, 1.0 / 3.0};
    const double axis[3] = {2.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0}; /* perpendicular to nc0 */
    const int N = 1000000;
    const double da = ALPHA_TOTAL / N;
    double ni[3] = {-nc0[0], -nc0[1], -nc0[2]}, nj[3] = {nc0[0], nc0[1], nc0[2]};
    double diss = 0.0, max_s_err = 0.0, max_f_err = 0.0, max_xi = 0.0, f_sat = NAN, a_sat = NAN;
    double max_xi_pre = 0.0;
    int first = -1;
    for (int k = 1; k <= N; k++) {
        double alpha = k * da, nc[3];
        pu_rotate(axis, alpha, nc0, nc);
        double sv[3], b;
        sliding_wada_displacement(ni, nj, nc, pc.ri, pc.rj, d, sv, &b);
        double Wb = sliding_wada_energy(pc.ks, sv) + rolling_wada_energy(pc.kr, pc.R, ni, nj);
        if (first < 0) {
            double s_exp = sum * sin(alpha);
            double e1 = fabs(norm3(sv) - s_exp) / s_exp;
            if (e1 > max_s_err)
                max_s_err = e1;
            double xi[3] = {ni[0] + nj[0], ni[1] + nj[1], ni[2] + nj[2]};
            if (pc.R * norm3(xi) > max_xi_pre)
                max_xi_pre = pc.R * norm3(xi);
            double fi[3] = {0, 0, 0}, mi[3] = {0, 0, 0}, mj[3] = {0, 0, 0};
            sliding_wada_force(pc.ks, sv, b, ni, nj, pc.ri, pc.rj, fi, mi, mj);
            double b_exp = (sum - sum * (1.0 - cos(alpha))) / d;
            double e2 = fabs(norm3(fi) - b_exp * pc.ks * s_exp) / (b_exp * pc.ks * s_exp);
            if (e2 > max_f_err)
                max_f_err = e2;
        }
        int mask = inelastic_wada_correct(ni, nj, nc, pc.ri, pc.rj, pc.s_crit, pc.xi_crit);
        CHECK(!(mask & INELASTIC_ROLLING));
        sliding_wada_displacement(ni, nj, nc, pc.ri, pc.rj, d, sv, &b);
        double Wa = sliding_wada_energy(pc.ks, sv) + rolling_wada_energy(pc.kr, pc.R, ni, nj);
        CHECK(Wb - Wa >= 0.0);
        diss += Wb - Wa;
        if ((mask & INELASTIC_SLIDING) && first < 0) {
            first = k;
            a_sat = alpha;
            double fi[3] = {0, 0, 0}, mi[3] = {0, 0, 0}, mj[3] = {0, 0, 0};
            sliding_wada_force(pc.ks, sv, b, ni, nj, pc.ri, pc.rj, fi, mi, mj);
            f_sat = norm3(fi);
            CHECK_CLOSE(b, 1.005128, 1e-5);
        }
        if (first > 0) {
            double xi[3] = {pc.R * (ni[0] + nj[0]), pc.R * (ni[1] + nj[1]), pc.R * (ni[2] + nj[2])};
            if (norm3(xi) > max_xi)
                max_xi = norm3(xi);
            CHECK(fabs(norm3(sv) - pc.s_crit) <= 1e-12 * pc.s_crit || !(mask & INELASTIC_SLIDING));
        }
    }
    double diss_exp = pc.ks * pc.s_crit * (sum * ALPHA_TOTAL - pc.s_crit);
    printf("sliding (kernels): saturation at alpha = %.6e rad (expected 2.1535e-3), force %.6e N (expected "
           "3.42762e-8), dissipated %.6e J (expected %.6e), max |xi| after corrections %.2e m\n",
           a_sat, f_sat, diss, diss_exp, max_xi);
    CHECK(first > 0);
    CHECK(max_s_err < 1e-9);
    CHECK(max_f_err < 1e-9);
    CHECK(max_xi_pre == 0.0);
    CHECK_NEAR(a_sat, asin(pc.s_crit / sum), 1.01 * da);
    CHECK_CLOSE(a_sat, 2.1535e-3, 3e-5);
    CHECK_CLOSE(f_sat, 3.42762e-8, 1e-5);
    CHECK(max_xi < 1e-12 * pc.xi_crit);
    CHECK_CLOSE(diss, diss_exp, 1e-3);
}

TEST(sliding_orbit_engine)
{
    dust_pair_constants pc = pu_ice_pc();
    const double d = 2.0 * pc.ri - pc.delta0, sum = pc.ri + pc.rj;
    dust_system sys;
    CHECK(pu_pair_system(&sys, d, 0.0, 1) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    const int N = 100000;
    const double da = ALPHA_TOTAL / N, dt = dust_sim_dt(s);
    const double axis[3] = {0, 0, 1};
    const double nc0[3] = {-1, 0, 0}; /* (x_0 - x_1)/d */
    double zero[3] = {0, 0, 0};
    const double *x = dust_sim_positions(s);
    double x1[3] = {x[3], x[4], x[5]};
    double f_sat = NAN, a_sat = NAN, max_xi = 0.0, max_d_err = 0.0;
    for (int k = 1; k <= N; k++) {
        double nc[3];
        pu_rotate(axis, k * da, nc0, nc);
        double u[3];
        for (int c = 0; c < 3; c++)
            u[c] = (x1[c] + d * nc[c] - x[c]) / dt;
        pu_drive(s, 0, u, zero);
        pu_drive(s, 1, zero, zero);
        if (pu_step(s, 1))
            break;
        double dd = sqrt(pow(x[0] - x[3], 2) + pow(x[1] - x[4], 2) + pow(x[2] - x[5], 2));
        if (fabs(dd - d) > max_d_err)
            max_d_err = fabs(dd - d);
        dust_counters c;
        dust_sim_counters(s, &c);
        if (c.inel_sliding > 0) {
            dust_contact_info ci;
            dust_sim_contact_info(s, 0, &ci);
            if (isnan(f_sat)) {
                f_sat = norm3(ci.force_i);
                a_sat = k * da;
            }
            double xi[3] = {pc.R * (ci.ni[0] + ci.nj[0]), pc.R * (ci.ni[1] + ci.nj[1]), pc.R * (ci.ni[2] + ci.nj[2])};
            if (norm3(xi) > max_xi)
                max_xi = norm3(xi);
        }
    }
    dust_energy en;
    dust_sim_energy(s, &en);
    dust_counters c;
    dust_sim_counters(s, &c);
    double diss_exp = pc.ks * pc.s_crit * (sum * ALPHA_TOTAL - pc.s_crit);
    printf("sliding (engine): saturation at alpha = %.6e rad, force %.6e N (expected 3.42762e-8), dissipated "
           "%.6e J (expected %.6e), max |xi| %.2e m, max |d - d0| %.2e m\n",
           a_sat, f_sat, en.inel_sliding, diss_exp, max_xi, max_d_err);
    CHECK(max_d_err < 1e-20);
    CHECK_NEAR(a_sat, asin(pc.s_crit / sum), 1.01 * da);
    CHECK_CLOSE(f_sat, 3.42762e-8, 1e-5);
    CHECK(max_xi < 1e-12 * pc.xi_crit);
    CHECK(c.inel_rolling == 0 && en.inel_rolling == 0.0);
    CHECK_CLOSE(en.inel_sliding, diss_exp, 1e-3);
    CHECK_CLOSE(en.u_sliding, 0.5 * pc.ks * pc.s_crit * pc.s_crit, 1e-9);
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(sliding_orbit_kernels);
    RUN(sliding_orbit_engine);
    return test_summary();
}
