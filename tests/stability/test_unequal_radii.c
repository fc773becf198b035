/*
 * test_unequal_radii.c -- a 2:1 pair through the exact inelastic correction
 * (issue 5 item 4; docs/model.md §2 mixing, §5, §6, §8, §13.6b, §13.7).
 *
 * A dust_system with two materials: ice spheres of radius 2 r1 (particle 0)
 * and r1 (particle 1), r1 = 0.1 um, at the JKR equilibrium distance of the
 * pair (r_0 + r_1 - delta_0 with the mixed constants of
 * dust_pair_constants_compute: R = (2/3) r1).  The appendix correction of
 * Wada et al. (2007) is O(1) wrong for unequal radii (§8); the exact one in
 * decoupled coordinates must hold for any radii.  Everything is checked
 * independently from the contact's pointers (dust_sim_contact_info) with the
 * §8 formulas tau = n - (n . n_c) n_c, s = r_i tau_i - r_j tau_j,
 * xi_t = R (tau_i + tau_j):
 *   - sliding drive (particle 1 orbits particle 0 at fixed distance, no spin;
 *     pair_util.h pu_drive): |s| never exceeds s_crit, and equals it to 1e-9
 *     after every step with a correction; the correction leaves the
 *     displacement within its limit alone: xi_t after the step equals, to
 *     1e-12 r1, the xi_t of the previous pointers rotated by this step's
 *     spins at the new positions (computed here, §4); pointers stay unit to
 *     1e-12; the booked dissipation is
 *     k_s s_crit ((r_0 + r_1) alpha_total - s_crit) within 2e-3 (§13.7 for
 *     any radii; steps of 0.002 s_crit, so the overshoot of the booking,
 *     ds/(2 s_crit) relative, is 1e-3);
 *   - rolling drive (gear mode for unequal radii, omega_1 = -(r_0/r_1)
 *     omega_0 about z: the contact point rolls without slipping): s is left
 *     alone by the correction (same prediction, 1e-12 r1) and stays far
 *     inside its limit, |xi_t| saturates at xi_crit to 1e-9, and the
 *     dissipation is k_r xi_crit (R Theta - xi_crit) within 2e-3, Theta the
 *     relative rotation (§13.6b);
 *   - a free oblique 2:1 collision with spins (3 m/s, offset 0.5 r1):
 *     momentum and angular momentum sum (m x x v + I omega) conserved to
 *     1e-12 of their scales (the lever arms r_0 != r_1 of the sliding
 *     torques, §5: M_i + M_j + (x_i - x_j) x F_i = 0), finite state.
 */
#include <math.h>
#include <stdio.h>

#include "cluster_util.h"
#include "testlib.h"

static dust_material ice_radius(double r)
{
    dust_material m = dust_material_ice();
    m.radius = r;
    return m;
}

/* The 2:1 pair at the equilibrium distance along x, particle 0 (big) at the
 * origin, with the initial contact (0, 1). */
static int pair21(dust_system *sys, dust_pair_constants *pc, double vrel)
{
    dust_material big = ice_radius(2e-7), small = ice_radius(1e-7);
    dust_pair_constants_compute(&big, &small, pc);
    if (dust_system_alloc(sys, 2, 1) != DUST_OK)
        return -1;
    sys->n_materials = 2;
    sys->materials[0] = big;
    sys->materials[1] = small;
    sys->material[0] = 0;
    sys->material[1] = 1;
    sys->x[3] = pc->ri + pc->rj - pc->delta0;
    sys->v[3] = -vrel;
    sys->contacts[0] = 0;
    sys->contacts[1] = 1;
    return 0;
}

static dust_sim *sim21(const dust_system *sys, double h)
{
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = dust_effects_default();
    p.time_step = h;
    p.threads = 1;
    dust_sim *s = NULL;
    char err[256] = "";
    if (dust_sim_new(&s, sys, &p, err, sizeof err) != DUST_OK)
        fprintf(stderr, "dust_sim_new: %s\n", err);
    return s;
}

/* s and xi_t (§8) of pointers ni, nj at the current positions. */
static void displacements_of(const dust_sim *s, const dust_pair_constants *pc, const double ni[3], const double nj[3],
                             double sv[3], double xv[3])
{
    const double *x = dust_sim_positions(s);
    double dx[3] = {x[0] - x[3], x[1] - x[4], x[2] - x[5]};
    double d = sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
    double nc[3] = {dx[0] / d, dx[1] / d, dx[2] / d};
    double ai = ni[0] * nc[0] + ni[1] * nc[1] + ni[2] * nc[2];
    double aj = nj[0] * nc[0] + nj[1] * nc[1] + nj[2] * nc[2];
    for (int c = 0; c < 3; c++) {
        double ti = ni[c] - ai * nc[c], tj = nj[c] - aj * nc[c];
        sv[c] = pc->ri * ti - pc->rj * tj;
        xv[c] = pc->R * (ti + tj);
    }
}

static double norm3(const double a[3])
{
    return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

/* One driven step with spins w0, w1 (rad/s, about fixed axes) and velocity u
 * of particle 1, checked against the prediction from the previous pointers:
 * rotate them by this step's rotations (Rodrigues, pair_util.h pu_rotate),
 * take s and xi_t at the new positions: that is the state before the
 * correction.  Returns |s|, |xi_t| after the step, the change of the
 * displacement the correction must not touch (*keep_err: of xi_t when
 * keep_xi, else of s), and the pointer norm error. */
typedef struct step_check {
    double s, xi, keep_err, norm_err;
} step_check;

static step_check driven_step(dust_sim *s, const dust_pair_constants *pc, const double u[3], const double w0[3],
                              const double w1[3], int keep_xi)
{
    step_check r = {NAN, NAN, NAN, NAN};
    const double zero[3] = {0, 0, 0};
    dust_contact_info c0, c1;
    if (dust_sim_contact_info(s, 0, &c0) != DUST_OK)
        return r;
    double dt = dust_sim_dt(s), ni[3], nj[3];
    double k0 = norm3(w0), k1 = norm3(w1);
    double ax0[3] = {0, 0, 1}, ax1[3] = {0, 0, 1};
    for (int c = 0; c < 3 && k0 > 0; c++)
        ax0[c] = w0[c] / k0;
    for (int c = 0; c < 3 && k1 > 0; c++)
        ax1[c] = w1[c] / k1;
    pu_rotate(ax0, k0 * dt, c0.ni, ni);
    pu_rotate(ax1, k1 * dt, c0.nj, nj);
    pu_drive(s, 0, zero, w0);
    pu_drive(s, 1, u, w1);
    if (pu_step(s, 1) || dust_sim_contact_info(s, 0, &c1) != DUST_OK)
        return r;
    double sp[3], xp[3], sa[3], xa[3];
    displacements_of(s, pc, ni, nj, sp, xp);  /* predicted, before the correction */
    displacements_of(s, pc, c1.ni, c1.nj, sa, xa); /* after it */
    double dd[3];
    for (int c = 0; c < 3; c++)
        dd[c] = keep_xi ? xa[c] - xp[c] : sa[c] - sp[c];
    r.s = norm3(sa);
    r.xi = norm3(xa);
    r.keep_err = norm3(dd);
    r.norm_err = fmax(fabs(norm3(c1.ni) - 1.0), fabs(norm3(c1.nj) - 1.0));
    return r;
}

TEST(sliding_drive_2_to_1)
{
    dust_system sys;
    dust_pair_constants pc;
    CHECK(pair21(&sys, &pc, 0.0) == 0);
    dust_sim *s = sim21(&sys, 0.01);
    dust_system_free(&sys);
    CHECK(s != NULL);
    if (!s)
        return;
    double d = pc.ri + pc.rj - pc.delta0, dt = dust_sim_dt(s);
    double dalpha = 0.002 * pc.s_crit / (pc.ri + pc.rj), alpha_total = 0.02;
    int steps = (int)ceil(alpha_total / dalpha);
    const double zero[3] = {0, 0, 0};
    double max_s = 0.0, max_xi = 0.0, max_norm = 0.0, max_sat = 0.0;
    int64_t prev = 0;
    for (int n = 1; n <= steps; n++) {
        const double *x = dust_sim_positions(s);
        double a = n * dalpha;
        double u[3] = {(d * cos(a) - x[3]) / dt, (d * sin(a) - x[4]) / dt, 0.0};
        step_check r = driven_step(s, &pc, u, zero, zero, 1);
        dust_counters c;
        dust_sim_counters(s, &c);
        max_s = fmax(max_s, r.s / pc.s_crit);
        max_xi = isnan(r.keep_err) ? NAN : fmax(max_xi, r.keep_err / 1e-7);
        max_norm = fmax(max_norm, r.norm_err);
        if (c.inel_sliding > prev)
            max_sat = fmax(max_sat, fabs(r.s / pc.s_crit - 1.0));
        prev = c.inel_sliding;
    }
    dust_energy e;
    dust_sim_energy(s, &e);
    double alpha = steps * dalpha;
    double expect = pc.ks * pc.s_crit * ((pc.ri + pc.rj) * alpha - pc.s_crit);
    printf("2:1 sliding: s_crit %.5e m, %lld corrections; max |s|/s_crit %.12f, after corrections |s|/s_crit - 1 "
           "within %.1e; xi_t changed by the correction at most %.1e r1; pointer norms within %.1e; dissipation "
           "%.6e J (expected %.6e, "
           "rel %.1e)\n",
           pc.s_crit, (long long)prev, max_s, max_sat, max_xi, max_norm, e.inel_sliding, expect,
           e.inel_sliding / expect - 1.0);
    CHECK(prev > 0);
    CHECK(max_s <= 1.0 + 1e-9);
    CHECK(max_sat < 1e-9);
    CHECK(max_xi < 1e-12);
    CHECK(max_norm < 1e-12);
    CHECK_CLOSE(e.inel_sliding, expect, 2e-3);
    CHECK(e.inel_rolling == 0.0 || e.inel_rolling < 1e-12 * expect);
    dust_sim_destroy(&s);
}

TEST(rolling_drive_2_to_1)
{
    dust_system sys;
    dust_pair_constants pc;
    CHECK(pair21(&sys, &pc, 0.0) == 0);
    dust_sim *s = sim21(&sys, 0.01);
    dust_system_free(&sys);
    CHECK(s != NULL);
    if (!s)
        return;
    double dt = dust_sim_dt(s);
    /* relative rotation per step 3 w dt, rolling travel R 3 w dt = 0.002 xi_crit */
    double w = 0.002 * pc.xi_crit / (3.0 * pc.R * dt), theta_total = 0.2;
    int steps = (int)ceil(theta_total / (3.0 * w * dt));
    const double zero[3] = {0, 0, 0}, w0[3] = {0, 0, w}, w1[3] = {0, 0, -(pc.ri / pc.rj) * w};
    double max_s = 0.0, max_keep = 0.0, max_xi = 0.0, max_sat = 0.0, max_norm = 0.0;
    int64_t prev = 0;
    for (int n = 1; n <= steps; n++) {
        step_check r = driven_step(s, &pc, zero, w0, w1, 0);
        dust_counters c;
        dust_sim_counters(s, &c);
        max_s = fmax(max_s, r.s / pc.s_crit);
        max_keep = isnan(r.keep_err) ? NAN : fmax(max_keep, r.keep_err / 1e-7);
        max_xi = fmax(max_xi, r.xi / pc.xi_crit);
        max_norm = fmax(max_norm, r.norm_err);
        if (c.inel_rolling > prev)
            max_sat = fmax(max_sat, fabs(r.xi / pc.xi_crit - 1.0));
        prev = c.inel_rolling;
    }
    dust_energy e;
    dust_sim_energy(s, &e);
    double theta = steps * 3.0 * w * dt;
    double expect = pc.kr * pc.xi_crit * (pc.R * theta - pc.xi_crit);
    printf("2:1 rolling: %lld corrections; s changed by the correction at most %.1e r1, max |s|/s_crit %.1e, max "
           "|xi_t|/xi_crit %.12f, after corrections within %.1e; pointer norms within %.1e; dissipation %.6e J "
           "(expected %.6e, rel %.1e)\n",
           (long long)prev, max_keep, max_s, max_xi, max_sat, max_norm, e.inel_rolling, expect,
           e.inel_rolling / expect - 1.0);
    CHECK(prev > 0);
    CHECK(max_keep < 1e-12);
    CHECK(max_s < 0.01);
    CHECK(max_xi <= 1.0 + 1e-9);
    CHECK(max_sat < 1e-9);
    CHECK(max_norm < 1e-12);
    CHECK_CLOSE(e.inel_rolling, expect, 2e-3);
    CHECK(e.inel_sliding < 1e-12 * expect);
    dust_sim_destroy(&s);
}

TEST(free_oblique_collision_2_to_1)
{
    dust_system sys;
    dust_pair_constants pc;
    CHECK(pair21(&sys, &pc, 0.0) == 0);
    /* start apart (no initial contact), offset and spinning */
    sys.n_contacts = 0;
    sys.x[3] = pc.ri + pc.rj + 2e-9;
    sys.x[4] = 0.5e-7;
    sys.v[3] = -3.0;
    sys.w[2] = 2e7;
    sys.w[3] = -5e7;
    sys.w[4] = 1e7;
    dust_sim *s = sim21(&sys, 0.02);
    dust_system_free(&sys);
    CHECK(s != NULL);
    if (!s)
        return;
    pu_mom m0 = pu_momentum(s);
    double p_err = 0.0, l_err = 0.0;
    int finite = 1;
    for (int k = 0; k < 200; k++) {
        CHECK(pu_step(s, 50) == 0);
        pu_mom m = pu_momentum(s);
        for (int c = 0; c < 3; c++) {
            p_err = fmax(p_err, fabs(m.P[c] - m0.P[c]) / m0.p_scale);
            l_err = fmax(l_err, fabs(m.L[c] - m0.L[c]) / m0.l_scale);
        }
        const double *v = dust_sim_velocities(s), *w = dust_sim_spins(s);
        for (int c = 0; c < 6; c++)
            finite &= isfinite(v[c]) && isfinite(w[c]);
    }
    dust_counters c;
    dust_sim_counters(s, &c);
    printf("2:1 oblique collision: %lld created, %lld deleted, %lld sliding / %lld rolling / %lld twisting "
           "corrections; |dP| %.1e, |dL| %.1e\n",
           (long long)c.created, (long long)c.deleted, (long long)c.inel_sliding, (long long)c.inel_rolling,
           (long long)c.inel_twisting, p_err, l_err);
    CHECK(c.created >= 1);
    CHECK(c.inel_sliding + c.inel_rolling > 0);
    CHECK(finite);
    CHECK(p_err < 1e-12);
    CHECK(l_err < 1e-12);
    dust_sim_destroy(&s);
}

int main(void)
{
    RUN(sliding_drive_2_to_1);
    RUN(rolling_drive_2_to_1);
    RUN(free_oblique_collision_2_to_1);
    return test_summary();
}
