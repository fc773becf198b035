/*
 * test_hard_cases.c -- hard cases and refusals of the engine
 * (docs/model.md §3, §10, §12, §13.3; dust.h error contract).
 *
 * Proves:
 *   - deep compression: a head-on pair at 100 m/s (overlap ~0.14 r1, a ~2 a0)
 *     stays finite, bounces with e = sqrt(1 - (v_s/v)^2) = 0.9982 within 0.01
 *     (§13.3, v >= 8 m/s), and its energy balance E_tot (§12) closes within
 *     (8/9 + 5/9) F_c v dt + 1e-4 E_kin(0), at h = 0.02 and 0.01, for touching
 *     phases 0.001, 0.5, 0.999.  Justification: creation and deletion are
 *     detected at step boundaries, so each booking of E_form = -U_N(delta_form)
 *     and E_break = U_N(-delta_c) misses the work of the force jump (8/9 F_c at
 *     touch, 5/9 F_c at break) over the part of a step between the true
 *     crossing and its detection: at most F v dt each (§10); the smooth
 *     velocity-Verlet error of the compression is O((omega dt)^2) and below
 *     1e-4 E_kin(0) for these steps;
 *   - coincident particle centres are refused by dust_sim_new with
 *     DUST_ECOINCIDENT (exactly coincident and 1e-4 (r_i + r_j) apart);
 *   - the stability limit: for ice with the full model it is about
 *     T_min/pi ~ 0.3 t_c (§10: fastest mode of a 13-particle fcc site about
 *     1.0 t_c); a step just beyond it is refused with DUST_ESTABILITY and a
 *     message that states the limit, a step just below is accepted, and a
 *     13-particle fcc site (the stiffest arrangement) run at 0.95 of the
 *     limit for 20000 steps stays bounded;
 *   - a non-finite velocity or spin injected between steps makes
 *     dust_sim_step return DUST_ENONFINITE with a message.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pair_util.h"
#include "testlib.h"

TEST(deep_compression_100_m_per_s)
{
    dust_pair_constants pc = pu_ice_pc();
    const double v = 100.0, hs[] = {0.02, 0.01}, ps[] = {0.001, 0.5, 0.999};
    double e_exp = sqrt(1.0 - pow(5.9545 / v, 2.0));
    CHECK_CLOSE(e_exp, 0.9982, 1e-4);
    for (int hi = 0; hi < 2; hi++)
        for (int pi = 0; pi < 3; pi++) {
            double h = hs[hi], dt = h * pu_ice_tc();
            dust_system sys;
            CHECK(pu_pair_system(&sys, 2.0 * pc.ri + v * dt * (10 + ps[pi]), v, 0) == 0);
            dust_effects e = pu_effects("none", 0.0);
            dust_sim *s = NULL;
            CHECK(pu_sim_new(&s, &sys, &e, h, 1) == DUST_OK);
            dust_system_free(&sys);
            if (!s)
                return;
            dust_energy e0, en;
            dust_sim_energy(s, &e0);
            double maxdev = 0.0, dmax = 0.0;
            int finite = 1, bounced = 0;
            for (int n = 0; n < 2000 && !bounced; n++) {
                if (pu_step(s, 1)) {
                    finite = 0;
                    break;
                }
                dust_sim_energy(s, &en);
                maxdev = fmax(maxdev, fabs(en.total - e0.total));
                const double *x = dust_sim_positions(s), *vel = dust_sim_velocities(s);
                for (int c = 0; c < 6; c++)
                    finite &= isfinite(x[c]) && isfinite(vel[c]);
                dmax = fmax(dmax, 2.0 * pc.ri - (x[3] - x[0]));
                dust_counters cnt;
                dust_sim_counters(s, &cnt);
                bounced = cnt.deleted > 0;
            }
            const double *vel = dust_sim_velocities(s);
            double e_rest = (vel[3] - vel[0]) / v;
            double tol = (13.0 / 9.0) * pc.fc * v * dt + 1e-4 * e0.kin_trans;
            printf("100 m/s, h = %g, p = %g: %s, e = %.4f (expected %.4f), deepest overlap %.4f r1, max |dE_tot| "
                   "%.2e E_kin(0) (tolerance %.2e)\n",
                   h, ps[pi], bounced ? "bounced" : "stuck", e_rest, e_exp, dmax / pc.ri, maxdev / e0.kin_trans,
                   tol / e0.kin_trans);
            CHECK(finite);
            CHECK(bounced);
            CHECK_NEAR(e_rest, e_exp, 0.01);
            CHECK(dmax > 0.1 * pc.ri && dmax < 0.2 * pc.ri);
            CHECK(maxdev < tol);
            dust_sim_destroy(&s);
        }
}

TEST(coincident_centres_refused)
{
    dust_pair_constants pc = pu_ice_pc();
    const double d[] = {0.0, 1e-4 * 2.0 * pc.ri};
    for (int k = 0; k < 2; k++) {
        dust_system sys;
        CHECK(pu_pair_system(&sys, d[k], 0.0, 0) == 0);
        dust_sim_params p = {.effects = pu_effects("none", 0.0), .time_step = 0.02, .threads = 1, .skin = 0.0};
        dust_sim *s = NULL;
        char err[256] = "";
        dust_status st = dust_sim_new(&s, &sys, &p, err, sizeof err);
        printf("centres %.1e m apart: %s (%s)\n", d[k], dust_strerror(st), err);
        CHECK(st == DUST_ECOINCIDENT);
        CHECK(s == NULL);
        CHECK(err[0] != '\0');
        dust_system_free(&sys);
    }
}

/* The 13-particle fcc site: a centre and its 12 nearest neighbours at the
 * equilibrium spacing, with all 12 centre bonds and the 24 shell bonds. */
static int fcc13(dust_system *sys)
{
    dust_pair_constants pc = pu_ice_pc();
    double dnn = 2.0 * pc.ri - pc.delta0, a = dnn / sqrt(2.0);
    double site[13][3] = {{0, 0, 0}};
    int n = 1;
    for (int i = -1; i <= 1; i++)
        for (int j = -1; j <= 1; j++)
            for (int k = -1; k <= 1; k++)
                if (abs(i) + abs(j) + abs(k) == 2) {
                    site[n][0] = a * i;
                    site[n][1] = a * j;
                    site[n][2] = a * k;
                    n++;
                }
    int pairs[78][2], np = 0;
    for (int p = 0; p < 13; p++)
        for (int q = p + 1; q < 13; q++) {
            double dd = sqrt(pow(site[p][0] - site[q][0], 2) + pow(site[p][1] - site[q][1], 2) +
                             pow(site[p][2] - site[q][2], 2));
            if (fabs(dd - dnn) < 1e-3 * dnn) {
                pairs[np][0] = p;
                pairs[np][1] = q;
                np++;
            }
        }
    if (np != 36 || dust_system_alloc(sys, 13, (size_t)np) != DUST_OK)
        return -1;
    sys->n_materials = 1;
    sys->materials[0] = dust_material_ice();
    memcpy(sys->x, site, sizeof site);
    for (int c = 0; c < np; c++) {
        sys->contacts[2 * c] = pairs[c][0];
        sys->contacts[2 * c + 1] = pairs[c][1];
    }
    return 0;
}

TEST(stability_limit)
{
    dust_system sys;
    CHECK(fcc13(&sys) == 0);
    dust_effects e = pu_effects("none", 0.0);
    double hmax = dust_stability_limit(&sys, &e);
    printf("stability limit (ice, full model): h < %.4f\n", hmax);
    CHECK(hmax > 0.25 && hmax < 0.35);
    dust_sim_params p = {.effects = e, .time_step = 1.01 * hmax, .threads = 1, .skin = 0.0};
    dust_sim *s = NULL;
    char err[256] = "", lim[32];
    CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_ESTABILITY);
    CHECK(s == NULL);
    snprintf(lim, sizeof lim, "%.4g", hmax);
    printf("refusal: %s\n", err);
    CHECK(strstr(err, lim) != NULL);
    /* just below the limit: accepted, and the fully coordinated site rings
     * without blowing up (random velocities 0.3 m/s, spins 3e6 rad/s) */
    uint64_t rng = 5u;
    for (size_t i = 0; i < sys.n; i++)
        for (int c = 0; c < 3; c++) {
            sys.v[3 * i + c] = 0.3 * pu_rand_sym(&rng);
            sys.w[3 * i + c] = 3e6 * pu_rand_sym(&rng);
        }
    p.time_step = 0.95 * hmax;
    CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_OK);
    if (s) {
        dust_energy e0, e1;
        dust_sim_energy(s, &e0);
        CHECK(pu_step(s, 20000) == 0);
        dust_sim_energy(s, &e1);
        double ek0 = e0.kin_trans + e0.kin_rot, ek1 = e1.kin_trans + e1.kin_rot;
        printf("fcc13 at h = %.4f: E_kin %.3e -> %.3e J, E_tot drift %.2e E_kin(0)\n", p.time_step, ek0, ek1,
               (e1.total - e0.total) / ek0);
        CHECK(isfinite(e1.total));
        /* bounded, not accurate: this close to the limit the velocity-Verlet
         * energy error of the fastest mode is of the order of its energy */
        CHECK(ek1 < 10.0 * ek0);
        CHECK(fabs(e1.total - e0.total) < ek0);
        dust_sim_destroy(&s);
    }
    dust_system_free(&sys);
}

TEST(nonfinite_state_detected)
{
    dust_pair_constants pc = pu_ice_pc();
    for (int k = 0; k < 3; k++) {
        dust_system sys;
        CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.1, 1) == 0);
        dust_effects e = pu_effects("none", 0.0);
        dust_sim *s = NULL;
        CHECK(pu_sim_new(&s, &sys, &e, 0.02, 1) == DUST_OK);
        dust_system_free(&sys);
        if (!s)
            return;
        CHECK(pu_step(s, 10) == 0);
        if (k == 0)
            dust_sim_velocities_mut(s)[1] = NAN;
        else if (k == 1)
            dust_sim_spins_mut(s)[5] = NAN;
        else
            dust_sim_velocities_mut(s)[3] = INFINITY;
        char err[256] = "";
        dust_status st = dust_sim_step(s, 5, err, sizeof err);
        printf("injected %s: %s (%s)\n", k == 0 ? "NaN velocity" : k == 1 ? "NaN spin" : "infinite velocity",
               dust_strerror(st), err);
        CHECK(st == DUST_ENONFINITE);
        CHECK(err[0] != '\0');
        dust_sim_destroy(&s);
    }
}

int main(void)
{
    RUN(deep_compression_100_m_per_s);
    RUN(coincident_centres_refused);
    RUN(stability_limit);
    RUN(nonfinite_state_detected);
    return test_summary();
}
