/*
 * test_oscillation.c -- small oscillations of a bound pair in the dynamic
 * engine (docs/model.md §10, §13.5, §13.6a, §13.8).
 *
 * The pair starts at equilibrium, d = 2 r1 - delta_0, with an initial
 * contact, and a tiny velocity or spin excites one mode.  Proves:
 *   - §13.5 normal mode: undamped period 2 pi sqrt(mu/k_n) = 1.2214e-9 s =
 *     4.464 t_c; viscous zeta = 0.05: ratio of successive maxima 0.7301,
 *     period 4.470 t_c; viscoelastic T_vis = 1e-12 s: ratio 0.6492, period
 *     4.474 t_c; each within 0.5% at h = 0.01;
 *   - §13.6a rolling gear mode (omega_i = -omega_j perpendicular to n_c,
 *     amplitude 2e-3 rad < xi_crit/r1): period 2 pi sqrt(0.8 m/k_r) =
 *     5.924e-9 s = 21.65 t_c within 0.5%; sliding stays 0, |xi| = r1 sin(theta)
 *     with theta the rotation of each sphere, no force, equal and opposite
 *     torques;
 *   - §13.8 twisting (opposite spins +-Omega about n_c): phi_t = 2 psi with psi
 *     the rotation of each sphere about n_c, period 2 pi sqrt(I/(2 k_t)) =
 *     4.837e-9 s = 17.68 t_c within 0.5%, no force, equal and opposite
 *     torques.
 * Periods are measured between interpolated zero crossings (or interpolated
 * maxima) over several cycles.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "effects/sliding_wada.h"
#include "pair_util.h"
#include "testlib.h"

/* Times of the upward zero crossings of y (linear interpolation). */
static int zero_crossings(const double *y, int n, double dt, double *t, int cap)
{
    int c = 0;
    for (int k = 1; k < n && c < cap; k++)
        if (y[k - 1] < 0.0 && y[k] >= 0.0)
            t[c++] = dt * (k - 1 + y[k - 1] / (y[k - 1] - y[k]));
    return c;
}

/* Interpolated local maxima of y (parabola through three samples). */
static int maxima(const double *y, int n, double dt, double *t, double *val, int cap)
{
    int c = 0;
    for (int k = 1; k + 1 < n && c < cap; k++) {
        if (!(y[k] > y[k - 1] && y[k] >= y[k + 1]))
            continue;
        double den = y[k - 1] - 2.0 * y[k] + y[k + 1];
        double off = 0.5 * (y[k - 1] - y[k + 1]) / den;
        t[c] = dt * (k + off);
        val[c] = y[k] - 0.25 * (y[k - 1] - y[k + 1]) * off;
        c++;
    }
    return c;
}

/* Normal mode: records delta - delta_0 for nsteps steps. */
static double *normal_series(const dust_effects *e, double h, int nsteps, double *dt_out)
{
    dust_pair_constants pc = pu_ice_pc();
    dust_system sys;
    if (pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 1e-3, 1))
        return NULL;
    dust_sim *s = NULL;
    dust_status st = pu_sim_new(&s, &sys, e, h, 1);
    dust_system_free(&sys);
    if (st != DUST_OK)
        return NULL;
    double *y = malloc((size_t)nsteps * sizeof *y);
    *dt_out = dust_sim_dt(s);
    for (int k = 0; k < nsteps; k++) {
        const double *x = dust_sim_positions(s);
        y[k] = (2.0 * pc.ri - (x[3] - x[0])) - pc.delta0;
        if (pu_step(s, 1)) {
            free(y);
            y = NULL;
            break;
        }
    }
    dust_sim_destroy(&s);
    return y;
}

static void check_normal_mode(const char *damping, double coef, double period_tc, double ratio)
{
    const int n = 6000; /* 60 t_c: 13 periods */
    double dt, tc = pu_ice_tc();
    dust_effects e = pu_effects(damping, coef);
    double *y = normal_series(&e, 0.01, n, &dt);
    CHECK(y != NULL);
    if (!y)
        return;
    double t[32], v[32];
    int m = maxima(y, n, dt, t, v, 32);
    CHECK(m >= 8);
    if (m >= 8) {
        double period = (t[m - 1] - t[0]) / (m - 1) / tc;
        double r = pow(v[7] / v[0], 1.0 / 7.0); /* mean ratio over 7 cycles */
        double r01 = v[1] / v[0];
        printf("normal mode, %s %g: period %.4f t_c (expected %.4g), ratio of maxima %.4f, first pair %.4f "
               "(expected %.4f)\n",
               damping, coef, period, period_tc, r, r01, ratio);
        CHECK_CLOSE(period, period_tc, 5e-3);
        CHECK_CLOSE(r, ratio, 5e-3);
        CHECK_CLOSE(r01, ratio, 5e-3);
    }
    free(y);
}

TEST(normal_mode_undamped)
{
    dust_pair_constants pc = pu_ice_pc();
    double T = 2.0 * PU_PI * sqrt(pc.mu / pc.kn);
    CHECK_CLOSE(T, 1.2214e-9, 5e-5);
    CHECK_CLOSE(T / pu_ice_tc(), 4.464, 2e-4);
    const int n = 6000;
    double dt;
    dust_effects e = pu_effects("none", 0.0);
    double *y = normal_series(&e, 0.01, n, &dt);
    CHECK(y != NULL);
    if (!y)
        return;
    double t[32];
    int c = zero_crossings(y, n, dt, t, 32);
    CHECK(c >= 10);
    if (c >= 10) {
        double period = (t[c - 1] - t[0]) / (c - 1);
        printf("normal mode, undamped: period %.5e s = %.4f t_c (expected 1.2214e-9 s = 4.464 t_c)\n", period,
               period / pu_ice_tc());
        CHECK_CLOSE(period, 1.2214e-9, 5e-3);
        CHECK_CLOSE(period / pu_ice_tc(), 4.464, 5e-3);
    }
    /* undamped: maxima keep their height */
    double tm[32], vm[32];
    int m = maxima(y, n, dt, tm, vm, 32);
    CHECK(m >= 8);
    if (m >= 8)
        CHECK_CLOSE(vm[m - 1], vm[0], 1e-3);
    free(y);
}

TEST(normal_mode_viscous)
{
    check_normal_mode("viscous", 0.05, 4.470, 0.7301);
}

TEST(normal_mode_viscoelastic)
{
    check_normal_mode("viscoelastic", 1e-12, 4.474, 0.6492);
}

TEST(rolling_gear_mode)
{
    dust_pair_constants pc = pu_ice_pc();
    double tc = pu_ice_tc(), m = pc.mi;
    double T_exp = 2.0 * PU_PI * sqrt(0.8 * m / pc.kr);
    CHECK_CLOSE(T_exp, 5.924e-9, 1e-4);
    CHECK_CLOSE(T_exp / tc, 21.65, 3e-4);
    double theta_max = 2e-3, Om = theta_max * 2.0 * PU_PI / T_exp;
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) == 0);
    sys.w[2] = Om;
    sys.w[5] = -Om;
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    const int n = 6000; /* 120 t_c: 5.5 periods */
    double dt = dust_sim_dt(s), I = dust_sim_inertia(s, 0);
    double *y = malloc(n * sizeof *y);
    double theta = 0.0, max_s = 0.0, max_xi_err = 0.0, max_f = 0.0, max_tsum = 0.0, max_xi = 0.0;
    for (int k = 0; k < n; k++) {
        y[k] = dust_sim_spins(s)[2];
        theta += dt * (dust_sim_spins(s)[2] + 0.5 * dt * dust_sim_torques(s)[2] / I); /* omega_half dt */
        CHECK(pu_step(s, 1) == 0);
        dust_contact_info ci;
        dust_sim_contact_info(s, 0, &ci);
        const double *x = dust_sim_positions(s);
        double dx[3] = {x[0] - x[3], x[1] - x[4], x[2] - x[5]};
        double d = sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
        double nc[3] = {dx[0] / d, dx[1] / d, dx[2] / d}, sv[3], b;
        sliding_wada_displacement(ci.ni, ci.nj, nc, pc.ri, pc.rj, d, sv, &b);
        double sn = sqrt(sv[0] * sv[0] + sv[1] * sv[1] + sv[2] * sv[2]);
        double xi[3] = {pc.R * (ci.ni[0] + ci.nj[0]), pc.R * (ci.ni[1] + ci.nj[1]), pc.R * (ci.ni[2] + ci.nj[2])};
        double xin = sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        double xi_exp = pc.ri * fabs(sin(theta));
        if (sn > max_s)
            max_s = sn;
        if (xin > max_xi)
            max_xi = xin;
        if (fabs(xin - xi_exp) > max_xi_err)
            max_xi_err = fabs(xin - xi_exp);
        double fn = sqrt(ci.force_i[0] * ci.force_i[0] + ci.force_i[1] * ci.force_i[1] +
                         ci.force_i[2] * ci.force_i[2]);
        if (fn > max_f)
            max_f = fn;
        double ts = 0.0, tn = 0.0;
        for (int c = 0; c < 3; c++) {
            ts += (ci.torque_i[c] + ci.torque_j[c]) * (ci.torque_i[c] + ci.torque_j[c]);
            tn += ci.torque_i[c] * ci.torque_i[c];
        }
        if (tn > 0.0 && sqrt(ts / tn) > max_tsum)
            max_tsum = sqrt(ts / tn);
    }
    double t[16];
    int c = zero_crossings(y, n, dt, t, 16);
    CHECK(c >= 4);
    if (c >= 4) {
        double period = (t[c - 1] - t[0]) / (c - 1);
        printf("rolling gear mode: period %.5e s = %.4f t_c (expected 5.924e-9 s = 21.65 t_c); max |s| = %.2e m, "
               "max |xi| = %.4e m, max ||xi| - r1 sin(theta)| = %.2e m, max |F| = %.2e F_c\n",
               period, period / tc, max_s, max_xi, max_xi_err, max_f / pc.fc);
        CHECK_CLOSE(period / tc, 21.65, 5e-3);
    }
    CHECK(max_xi > 0.9 * pc.ri * sin(theta_max) && max_xi < pc.xi_crit);
    CHECK(max_s < 1e-12 * pc.s_crit);
    CHECK(max_xi_err < 1e-9 * max_xi);
    CHECK(max_f < 1e-10 * pc.fc);
    CHECK(max_tsum < 1e-12);
    dust_counters cnt;
    dust_sim_counters(s, &cnt);
    CHECK(cnt.inel_rolling == 0 && cnt.inel_sliding == 0);
    free(y);
    dust_sim_destroy(&s);
}

TEST(twisting_mode)
{
    dust_pair_constants pc = pu_ice_pc();
    double tc = pu_ice_tc(), I = 0.4 * pc.mi * pc.ri * pc.ri;
    double T_exp = 2.0 * PU_PI * sqrt(I / (2.0 * pc.kt));
    CHECK_CLOSE(T_exp, 4.837e-9, 1e-4);
    CHECK_CLOSE(T_exp / tc, 17.68, 3e-4);
    double psi_max = 5e-3, Om = psi_max * 2.0 * PU_PI / T_exp; /* phi_t max = 0.01 < phi_t,crit */
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) == 0);
    sys.w[0] = Om;
    sys.w[3] = -Om;
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *s = NULL;
    CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
    dust_system_free(&sys);
    if (!s)
        return;
    const int n = 5000; /* 100 t_c: 5.7 periods */
    double dt = dust_sim_dt(s);
    double *y = malloc(n * sizeof *y);
    double psi = 0.0, max_phi_err = 0.0, max_phi = 0.0, max_f = 0.0, max_tsum = 0.0;
    for (int k = 0; k < n; k++) {
        const double *w = dust_sim_spins(s);
        y[k] = w[0];
        /* rotation of sphere 0 about n_c = -e_x during the step */
        psi += -dt * (w[0] + 0.5 * dt * dust_sim_torques(s)[0] / I);
        CHECK(pu_step(s, 1) == 0);
        dust_contact_info ci;
        dust_sim_contact_info(s, 0, &ci);
        if (fabs(ci.phi_t - 2.0 * psi) > max_phi_err)
            max_phi_err = fabs(ci.phi_t - 2.0 * psi);
        if (fabs(ci.phi_t) > max_phi)
            max_phi = fabs(ci.phi_t);
        double fn = sqrt(ci.force_i[0] * ci.force_i[0] + ci.force_i[1] * ci.force_i[1] +
                         ci.force_i[2] * ci.force_i[2]);
        if (fn > max_f)
            max_f = fn;
        double ts = 0.0, tn = 0.0;
        for (int c = 0; c < 3; c++) {
            ts += (ci.torque_i[c] + ci.torque_j[c]) * (ci.torque_i[c] + ci.torque_j[c]);
            tn += ci.torque_i[c] * ci.torque_i[c];
        }
        if (tn > 0.0 && sqrt(ts / tn) > max_tsum)
            max_tsum = sqrt(ts / tn);
    }
    double t[16];
    int c = zero_crossings(y, n, dt, t, 16);
    CHECK(c >= 4);
    if (c >= 4) {
        double period = (t[c - 1] - t[0]) / (c - 1);
        printf("twisting mode: period %.5e s = %.4f t_c (expected 4.837e-9 s = 17.68 t_c); max |phi_t| = %.4e, "
               "max |phi_t - 2 psi| = %.2e rad\n",
               period, period / tc, max_phi, max_phi_err);
        CHECK_CLOSE(period / tc, 17.68, 5e-3);
    }
    CHECK(max_phi > 0.9 * 2.0 * psi_max && max_phi < pc.phit_crit);
    CHECK(max_phi_err < 1e-12 * max_phi);
    CHECK(max_f < 1e-10 * pc.fc);
    CHECK(max_tsum < 1e-12);
    free(y);
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(normal_mode_undamped);
    RUN(normal_mode_viscous);
    RUN(normal_mode_viscoelastic);
    RUN(rolling_gear_mode);
    RUN(twisting_mode);
    return test_summary();
}
