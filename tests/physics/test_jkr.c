/*
 * test_jkr.c -- the JKR normal force (docs/model.md §2, §3, §13.1,
 * §13.2, §13.13).
 *
 * Proves:
 *   - the ice pair constants of the §2 table, to the digits printed there;
 *   - §13.1: the JKR root q = a/a0 at the listed delta/delta_0 (from several
 *     starting guesses), residual < 1e-14, the special points of §3 (q, F_N,
 *     U_N) to 1e-12 against their closed forms, and the static pair at
 *     d = 2 r1 - delta_0 (a = a0, |F_N| < 1e-12 F_c) in the engine;
 *   - §13.2: quasi-static pull-off under displacement control through the
 *     engine: the force curve of §3 (minimum -F_c at -4.0491e-10 m), deletion
 *     only beyond -delta_c, work from equilibrium to break = E_break within
 *     1e-3 with 1e4 steps, and the force at first touch -(8/9) F_c;
 *   - §13.13: F_N(delta) agrees with the JKR law written as in LAMMPS'
 *     granular JKR model (E = E*, cohesion = gamma), with the contact radius
 *     from a closed-form (Ferrari) solution of the quartic derived here, down
 *     to that model's break point -0.48075 delta_c.
 * Expected values are the numbers and closed forms of docs/model.md; the
 * reference root is an independent bisection (pair_util.h).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "effects/normal_jkr.h"
#include "pair_util.h"
#include "testlib.h"

/* §2 table, to the printed digits (tolerance: half a unit of the last digit). */
TEST(ice_pair_constants_match_table)
{
    dust_pair_constants pc = pu_ice_pc();
    CHECK_CLOSE(pc.R, 5.000e-8, 1e-4);
    CHECK_CLOSE(pc.mu, 2.0944e-18, 3e-5);
    CHECK_CLOSE(pc.mi, 4.18879e-18, 2e-6);
    CHECK_CLOSE(0.4 * pc.mi * pc.ri * pc.ri, 1.67552e-32, 3e-6);
    CHECK_CLOSE(pc.estar, 3.73333e9, 2e-6);
    CHECK_CLOSE(pc.gstar, 8.000e8, 1e-4);
    CHECK_CLOSE(pc.gtw, 1.400e9, 1e-4);
    CHECK_CLOSE(pc.a0, 1.23712e-8, 5e-6);
    CHECK_CLOSE(pc.delta0, 1.02031e-9, 5e-6);
    CHECK_CLOSE(pc.deltac, 8.42248e-10, 1e-6);
    CHECK_CLOSE(pc.deltac / pc.delta0, 0.825482, 1e-6);
    CHECK_CLOSE(pc.fc, 4.71239e-8, 2e-6);
    CHECK_CLOSE(pc.fc * pc.deltac, 3.96900e-17, 2e-6);
    CHECK_CLOSE(pc.kn, 55.423, 1e-5);
    CHECK_CLOSE(pc.kn, 1.2 * pc.fc / pc.delta0, 1e-12); /* (6/5) F_c/delta_0 */
    CHECK_CLOSE(pc.ks, 79.1757, 1e-6);
    CHECK_CLOSE(pc.kr, 3.76991, 2e-6);
    CHECK_CLOSE(pc.kt, 1.41372e-14, 5e-6);
    CHECK_CLOSE(pc.s_crit, 4.30705e-10, 2e-6);
    CHECK_CLOSE(pc.xi_crit, 8.0e-10, 1e-12);
    CHECK_CLOSE(pc.phit_crit, 1.98944e-2, 3e-6);
    CHECK_CLOSE(pc.ks * pc.s_crit, 3.41014e-8, 2e-6);
    CHECK_CLOSE(pc.kr * pc.R * pc.xi_crit, 1.50796e-16, 4e-6);
    CHECK_CLOSE(pc.kt * pc.phit_crit, 2.81250e-16, 2e-6);
    CHECK_CLOSE(pc.un_break / (pc.fc * pc.deltac), 4.0 / 45.0, 1e-12);
    CHECK_CLOSE(pu_ice_tc(), 2.73617e-10, 2e-6);
}

/* §13.1: roots at the listed overlaps, from several starting guesses. */
TEST(jkr_roots)
{
    const double D[] = {-0.8254, -0.5, 0.0, 0.5, 1.0, 2.0, 10.0};
    const double q_exp[] = {0.307122, 0.586373, 0.763143, 0.892448, 1.0, 1.179246, 2.071943};
    const double starts[] = {1.0, 0.5504, 0.56, 0.8, 1.5, 3.0};
    for (size_t i = 0; i < sizeof D / sizeof D[0]; i++) {
        for (size_t k = 0; k < sizeof starts / sizeof starts[0]; k++) {
            double s = jkr_solve_s(D[i], starts[k]);
            double q = s * s;
            CHECK_NEAR(q, q_exp[i], 5e-7); /* six printed decimals */
            double res = 3.0 * q * q - 2.0 * sqrt(q) - D[i];
            CHECK(fabs(res) < 1e-14);
            CHECK_CLOSE(q, pu_jkr_q(D[i]), 1e-12); /* independent bisection */
        }
    }
    /* continuation: the previous step's root as the start, along a sweep */
    double s = 1.0;
    for (int k = 0; k <= 2000; k++) {
        double Dk = -0.8254 + k * (10.8254 / 2000.0);
        s = jkr_solve_s(Dk, s);
        CHECK(fabs(3.0 * s * s * s * s - 2.0 * s - Dk) < 1e-14);
    }
}

/* §3 special points to 1e-12 against their closed forms. */
TEST(jkr_special_points)
{
    /* touching: delta = 0 */
    double s = jkr_solve_s(0.0, 1.0);
    CHECK_CLOSE(s * s, pow(2.0 / 3.0, 2.0 / 3.0), 1e-12);
    CHECK_CLOSE(jkr_force_over_fc(s), -8.0 / 9.0, 1e-12);
    CHECK_CLOSE(jkr_energy_over_fcdc(s), -0.8 * cbrt(32.0 / 27.0), 1e-12);
    CHECK_CLOSE(jkr_energy_over_fcdc(s), -0.846614, 1e-6);
    /* equilibrium: delta = delta_0 */
    s = jkr_solve_s(1.0, 0.7);
    CHECK_CLOSE(s * s, 1.0, 1e-12);
    CHECK(fabs(jkr_force_over_fc(s)) < 1e-12);
    CHECK_CLOSE(jkr_energy_over_fcdc(s), -0.8 * cbrt(6.0), 1e-12);
    CHECK_CLOSE(jkr_energy_over_fcdc(s), -1.453696, 1e-6);
    /* force minimum: q = 2^(-2/3) at D = 3 q^2 - 2 sqrt(q) = -2^(-4/3) */
    double Dp = -pow(2.0, -4.0 / 3.0);
    s = jkr_solve_s(Dp, 1.0);
    CHECK_CLOSE(s * s, pow(2.0, -2.0 / 3.0), 1e-12);
    CHECK_CLOSE(jkr_force_over_fc(s), -1.0, 1e-12);
    double fl = jkr_force_over_fc(jkr_solve_s(Dp - 1e-4, 1.0));
    double fr = jkr_force_over_fc(jkr_solve_s(Dp + 1e-4, 1.0));
    CHECK(fl > -1.0 && fr > -1.0);
    dust_pair_constants pc = pu_ice_pc();
    CHECK_CLOSE(Dp * pc.delta0 / pc.deltac, -0.480750, 1e-6);
    CHECK_CLOSE(Dp * pc.delta0, -4.0491e-10, 2e-5);
    /* breaking: delta = -delta_c, q = 6^(-2/3).  The root is a double root of
     * the quartic there (f' = 0), so a D rounded by 1e-16 moves q by
     * sqrt(1e-16) ~ 1e-8: the closed-form D is checked to 1e-7, the force and
     * energy at q = 6^(-2/3) to 1e-12. */
    double Dc = -1.5 * pow(6.0, -1.0 / 3.0);
    CHECK_CLOSE(Dc, -pc.deltac / pc.delta0, 1e-12);
    s = jkr_solve_s(Dc, 1.0);
    CHECK_CLOSE(s * s, pow(6.0, -2.0 / 3.0), 1e-7);
    double smin = pow(6.0, -1.0 / 3.0);
    CHECK_CLOSE(jkr_force_over_fc(smin), -5.0 / 9.0, 1e-12);
    CHECK_CLOSE(jkr_energy_over_fcdc(smin), 4.0 / 45.0, 1e-12);
    CHECK_CLOSE(pu_un_over_fcdc(pow(6.0, -2.0 / 3.0)), 4.0 / 45.0, 1e-12);
    /* the kernel's s-forms agree with the q-forms of §3 across the branch */
    for (int k = 0; k <= 100; k++) {
        double D = Dc + k * (12.0 - Dc) / 100.0;
        double q = pu_jkr_q(D);
        double sk = jkr_solve_s(D, 1.0);
        CHECK_NEAR(jkr_force_over_fc(sk), pu_fn_over_fc(q), 1e-9 * (1.0 + fabs(pu_fn_over_fc(q))));
        CHECK_NEAR(jkr_energy_over_fcdc(sk), pu_un_over_fcdc(q), 1e-9 * (1.0 + fabs(pu_un_over_fcdc(q))));
    }
    /* touch-to-break hysteresis loss and E_break of §2/§3 */
    CHECK_CLOSE(4.0 / 45.0 + 0.8 * cbrt(32.0 / 27.0), 0.935503, 1e-6);
    CHECK_CLOSE(4.0 / 45.0 + 0.8 * cbrt(6.0), 1.542585, 1e-6);
}

/* §13.1: static pair at d = 2 r1 - delta_0 in the engine. */
TEST(static_pair_at_equilibrium)
{
    dust_pair_constants pc = pu_ice_pc();
    double d = 2.0 * pc.ri - pc.delta0;
    CHECK_CLOSE(d, 1.989797e-7, 5e-7);
    dust_system sys;
    CHECK(pu_pair_system(&sys, d, 0.0, 1) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    for (int step = 0; step < 3; step++) {
        dust_contact_info ci;
        CHECK(dust_sim_contact_info(s, 0, &ci) == DUST_OK);
        CHECK_CLOSE(ci.a, pc.a0, 1e-12);
        CHECK(fabs(ci.force_i[0]) < 1e-12 * pc.fc);
        CHECK(fabs(dust_sim_forces(s)[0]) < 1e-12 * pc.fc);
        CHECK(pu_step(s, 100) == 0);
    }
    dust_sim_destroy(&s);
}

/* §13.2: quasi-static pull-off, displacement control, 1e4 steps from
 * delta_0 to -delta_c, then a few more. */
TEST(pull_off_displacement_control)
{
    dust_pair_constants pc = pu_ice_pc();
    const int N = 10000;
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    double dt = dust_sim_dt(s);
    double step_sep = (pc.delta0 + pc.deltac) / N; /* separation increment per step */
    double u0[3] = {-0.5 * step_sep / dt, 0, 0}, u1[3] = {0.5 * step_sep / dt, 0, 0};
    double zero[3] = {0, 0, 0};
    dust_energy en;
    dust_sim_energy(s, &en);
    CHECK_CLOSE(en.u_normal / (pc.fc * pc.deltac), -0.8 * cbrt(6.0), 1e-12);
    double fprev = 0.0, dprev = pc.delta0, work = 0.0;
    double fmin = 0.0, dmin = 0.0, last_delta_in_contact = pc.delta0, first_delta_deleted = NAN;
    double max_dev = 0.0, f_at_break = NAN;
    int deleted_at = -1, bad_exist = 0;
    for (int k = 1; k <= N + 5; k++) {
        pu_drive(s, 0, u0, zero);
        pu_drive(s, 1, u1, zero);
        if (pu_step(s, 1))
            break;
        const double *x = dust_sim_positions(s);
        double delta = 2.0 * pc.ri - (x[3] - x[0]);
        dust_counters c;
        dust_sim_counters(s, &c);
        if (c.contacts == 1) {
            dust_contact_info ci;
            dust_sim_contact_info(s, 0, &ci);
            double fn = -ci.force_i[0]; /* n_c = -e_x */
            double fref = pc.fc * pu_fn_over_fc(pu_jkr_q(delta / pc.delta0));
            double dev = fabs(fn - fref) / pc.fc;
            if (dev > max_dev)
                max_dev = dev;
            work += 0.5 * (fn + fprev) * (delta - dprev); /* drive work = int F_N d(delta) */
            fprev = fn;
            dprev = delta;
            last_delta_in_contact = delta;
            f_at_break = fn;
            if (fn < fmin) {
                fmin = fn;
                dmin = delta;
            }
            if (delta < -pc.deltac)
                bad_exist = 1; /* must have been deleted */
        } else if (deleted_at < 0) {
            deleted_at = k;
            first_delta_deleted = delta;
        }
    }
    CHECK(bad_exist == 0);
    CHECK(deleted_at > 0);
    CHECK(last_delta_in_contact >= -pc.deltac);
    CHECK(first_delta_deleted < -pc.deltac);
    CHECK(first_delta_deleted - (-pc.deltac) > -1.5 * step_sep); /* deleted at the first step beyond */
    CHECK(max_dev < 1e-9);
    CHECK_CLOSE(fmin, -4.71239e-8, 1e-5);
    CHECK(fmin >= -pc.fc * (1.0 + 1e-12));
    CHECK_NEAR(dmin, -4.0491e-10, 2.0 * step_sep);
    /* near -delta_c the force approaches -(5/9) F_c; one step (1.9e-13 m)
     * before the break point it is within 0.02 F_c (square-root branch) */
    CHECK_NEAR(f_at_break / pc.fc, -5.0 / 9.0, 0.02);
    /* the trapezoid misses the last partial step to -delta_c: add it with
     * the force at -delta_c */
    work += 0.5 * (fprev + (-5.0 / 9.0) * pc.fc) * (-pc.deltac - dprev);
    CHECK_CLOSE(work, 6.1225e-17, 1e-3);
    CHECK_CLOSE(work, 6.12252e-17, 1e-3);
    dust_sim_energy(s, &en);
    CHECK_CLOSE(en.broken / (pc.fc * pc.deltac), 4.0 / 45.0, 1e-12);
    CHECK(en.u_normal == 0.0);
    printf("pull-off: F_min = %.6e N at delta = %.5e m (expected -4.71239e-8 at -4.0491e-10), work = %.6e J "
           "(expected 6.1225e-17), deleted at delta/delta_c = %.6f\n",
           fmin, dmin, work, first_delta_deleted / pc.deltac);
    dust_sim_destroy(&s);
}

/* §13.2: the force at first touch is -(8/9) F_c; E_form = -U_N(delta_form). */
TEST(force_at_first_touch)
{
    dust_pair_constants pc = pu_ice_pc();
    double h = 0.02, dt = h * pu_ice_tc(), v = 1e-3;
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri + v * dt * 10.5, v, 0) == 0);
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, h, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    int created = 0;
    for (int k = 0; k < 20 && !created; k++) {
        CHECK(pu_step(s, 1) == 0);
        dust_counters c;
        dust_sim_counters(s, &c);
        if (c.contacts == 0) {
            CHECK(dust_sim_forces(s)[0] == 0.0);
            continue;
        }
        created = 1;
        dust_contact_info ci;
        dust_sim_contact_info(s, 0, &ci);
        CHECK(ci.delta > 0.0 && ci.delta < v * dt);
        CHECK_CLOSE(-ci.force_i[0], -8.0 / 9.0 * pc.fc, 1e-5);
        CHECK_CLOSE(-ci.force_i[0], pc.fc * pu_fn_over_fc(pu_jkr_q(ci.delta / pc.delta0)), 1e-12);
        dust_energy en;
        dust_sim_energy(s, &en);
        CHECK_CLOSE(en.formed / (pc.fc * pc.deltac), 0.846614, 1e-5);
        CHECK_CLOSE(en.formed, -en.u_normal, 1e-12);
    }
    CHECK(created);
    dust_sim_destroy(&s);
}

/* Contact radius a (m) of the JKR relation delta = a^2/R - sqrt(4 pi gamma a / E*)
 * by Ferrari's method: with x = sqrt(a), x^4 - p x - c = 0, p = R sqrt(4 pi
 * gamma / E*), c = delta R.  (x^2 + m)^2 = 2 m x^2 + p x + c + m^2 is a perfect
 * square when m^3 + c m - p^2/8 = 0 (one positive root, Cardano or the
 * trigonometric form); then x = (sqrt(2m) + sqrt(2p/sqrt(2m) - 2m))/2 is the
 * larger (stable) root. */
static double ferrari_contact_radius(double delta, double R, double gamma, double estar)
{
    double p = R * sqrt(4.0 * PU_PI * gamma / estar), c = delta * R;
    double Q = -p * p / 8.0, P = c;
    double disc = 0.25 * Q * Q + P * P * P / 27.0;
    double m;
    if (disc >= 0.0) {
        double sd = sqrt(disc);
        m = cbrt(-0.5 * Q + sd) + cbrt(-0.5 * Q - sd);
    } else {
        double r = sqrt(-P / 3.0);
        double arg = (3.0 * Q / (2.0 * P)) * sqrt(-3.0 / P);
        if (arg > 1.0)
            arg = 1.0;
        if (arg < -1.0)
            arg = -1.0;
        m = 2.0 * r * cos(acos(arg) / 3.0);
    }
    double w = sqrt(2.0 * m);
    double x = 0.5 * (w + sqrt(2.0 * p / w - 2.0 * m));
    return x * x;
}

/* §13.13: F_N(delta) equals the JKR law in the LAMMPS granular form
 * F = (4/3) E* a^3/R - 2 pi a^2 sqrt(4 gamma E* / (pi a)) with E = E*,
 * cohesion = gamma, down to that model's break point. */
TEST(jkr_cross_check_lammps_form)
{
    /* inputs of §2, evaluated here independently of material.c */
    const double r1 = 1.0e-7, E = 7.0e9, nu = 0.25, gamma = 0.1;
    const double R = 0.5 * r1, estar = E / (2.0 * (1.0 - nu * nu));
    const double a0 = cbrt(9.0 * PU_PI * gamma * R * R / estar), delta0 = a0 * a0 / (3.0 * R);
    const double deltac = a0 * a0 / (2.0 * cbrt(6.0) * R), fc = 3.0 * PU_PI * gamma * R;
    /* that model's break distance: the force minimum, at a_p = (9 pi gamma
     * R^2 / (4 E*))^(1/3): delta_p = a_p^2/R - 2 sqrt(pi gamma a_p / E*) */
    double ap = cbrt(9.0 * PU_PI * gamma * R * R / (4.0 * estar));
    double dp = ap * ap / R - 2.0 * sqrt(PU_PI * gamma * ap / estar);
    CHECK_CLOSE(dp / deltac, -0.480750, 1e-6);
    double maxdev = 0.0;
    for (int k = 0; k <= 4000; k++) {
        double delta = dp + k * (10.0 * delta0 - dp) / 4000.0;
        double a = ferrari_contact_radius(delta, R, gamma, estar);
        double f_lmp = (4.0 / 3.0) * estar * a * a * a / R -
                       2.0 * PU_PI * a * a * sqrt(4.0 * gamma * estar / (PU_PI * a));
        double s = jkr_solve_s(delta / delta0, 1.0);
        double f_us = fc * jkr_force_over_fc(s);
        double dev = fabs(f_us - f_lmp) / fc;
        if (dev > maxdev)
            maxdev = dev;
        CHECK_CLOSE(a0 * s * s, a, 1e-9);
    }
    CHECK(maxdev < 1e-9);
    printf("LAMMPS-form JKR: max |F_N - F_lammps| = %.3g F_c over [-0.48075 delta_c, 10 delta_0]\n", maxdev);
}

int main(void)
{
    RUN(ice_pair_constants_match_table);
    RUN(jkr_roots);
    RUN(jkr_special_points);
    RUN(static_pair_at_equilibrium);
    RUN(pull_off_displacement_control);
    RUN(force_at_first_touch);
    RUN(jkr_cross_check_lammps_form);
    return test_summary();
}
