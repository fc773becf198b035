/*
 * test_partial_effects.c -- the pointer guard of partial effect sets
 * (shared/design/docs/model.md §4, §8; core/effects/inelastic_wada.h).
 *
 * With sliding on and rolling off (or the reverse) nothing resists the free
 * mode, so the pointers of a contact that rolls (slides) freely would tilt
 * without bound.  Past 90 degrees the rebuild of §8, n' = tau' -+
 * sqrt(1 - |tau'|^2) n_c, is NaN (|tau'| > 1) or puts the pointer back in
 * the wrong hemisphere (a fold: the stored tilt jumps from beyond 90 degrees
 * to below it).  The guard holds the free displacement at the limit its
 * spring would have, books nothing for it and counts no event.
 *
 * Two ice spheres at equilibrium distance, positions fixed, spins imposed
 * through the engine (kinematic drive, pair_util.h pu_drive), h = 0.02:
 *   A  sliding on, rolling off.  Phase 1: gear mode (counter-rotation about
 *      z, pure rolling) through a relative rotation of 200 degrees, each
 *      pointer by 100 degrees; phase 2: co-rotation about z (pure slip)
 *      through a slip of L = 20 s_crit, so the sliding correction runs
 *      while the free rolling displacement is large.
 *   B  rolling on, sliding off.  Phase 1: co-rotation through 200 degrees of
 *      each sphere (free slip); phase 2: gear mode through a relative
 *      rotation of pi/2, so the rolling correction runs.
 * At every step: pointers finite and unit to 1e-12, each in its own
 * hemisphere (n_i . n_c < 0 < n_j . n_c: no fold), the free displacement at
 * most its limit and the spring's at most its own (1e-9 relative: round-off
 * of the rebuild), no correction counted or energy booked for the free mode
 * and none stored in it.  At the end, the spring mode's dissipation of
 * phase 2 against the small-step limits of §13.6-7: k_s s_crit (L - s_crit)
 * (A) and k_r xi_crit (pi R/2 - xi_crit) (B), within 1e-3 as there (the
 * free mode's pointers tilt by at most xi_crit/r1 = 8e-3 rad or
 * s_crit/(2 r1) = 2e-3 rad, which changes the projected displacements by
 * 1 - cos(tilt) < 4e-5).  And a material whose limits would allow a tilt
 * |tau'| >= 1 is refused when pointers exist.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pair_util.h"
#include "testlib.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

typedef struct drive_check {
    double max_unit_err;   /* max ||n| - 1| */
    double min_hemi;       /* min of -n_i.n_c and n_j.n_c */
    double max_s, max_xi;  /* max |s|, |xi_t| over the steps (tangential parts, lab frame) */
    int bad;               /* a non-finite pointer or a step that failed */
} drive_check;

/* Steps the pair n times with spins w_i, w_j (rad/s) about fixed positions
 * and folds the per-step checks into c. */
static void drive(dust_sim *s, const double wi[3], const double wj[3], int n, drive_check *c)
{
    const double zero[3] = {0, 0, 0};
    for (int k = 0; k < n && !c->bad; k++) {
        pu_drive(s, 0, zero, wi);
        pu_drive(s, 1, zero, wj);
        if (pu_step(s, 1)) {
            c->bad = 1;
            break;
        }
        dust_contact_info ci;
        if (dust_sim_contact_info(s, 0, &ci) != DUST_OK) {
            c->bad = 1;
            break;
        }
        const double *x = dust_sim_positions(s);
        double nc[3] = {x[0] - x[3], x[1] - x[4], x[2] - x[5]};
        double dn = norm3(nc);
        for (int q = 0; q < 3; q++)
            nc[q] /= dn;
        for (int q = 0; q < 3; q++)
            if (!isfinite(ci.ni[q]) || !isfinite(ci.nj[q]))
                c->bad = 1;
        c->max_unit_err = fmax(c->max_unit_err, fmax(fabs(norm3(ci.ni) - 1.0), fabs(norm3(ci.nj) - 1.0)));
        c->min_hemi = fmin(c->min_hemi, fmin(-dot3(ci.ni, nc), dot3(ci.nj, nc)));
        double ti[3], tj[3], sv[3], xi[3];
        double r = dust_sim_radius(s, 0), R = 0.5 * r;
        for (int q = 0; q < 3; q++) {
            ti[q] = ci.ni[q] - dot3(ci.ni, nc) * nc[q];
            tj[q] = ci.nj[q] - dot3(ci.nj, nc) * nc[q];
            sv[q] = r * (ti[q] - tj[q]);
            xi[q] = R * (ti[q] + tj[q]);
        }
        c->max_s = fmax(c->max_s, norm3(sv));
        c->max_xi = fmax(c->max_xi, norm3(xi));
    }
}

static dust_sim *pair_sim(const char *sliding, const char *rolling)
{
    dust_pair_constants pc = pu_ice_pc();
    dust_system sys;
    if (pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) != 0)
        return NULL;
    dust_effects e = pu_effects("none", 0.0);
    snprintf(e.name[DUST_KIND_SLIDING], DUST_EFFECT_NAME_MAX, "%s", sliding);
    snprintf(e.name[DUST_KIND_ROLLING], DUST_EFFECT_NAME_MAX, "%s", rolling);
    dust_sim *s = NULL;
    dust_status st = pu_sim_new(&s, &sys, &e, 0.02, 1);
    dust_system_free(&sys);
    return st == DUST_OK ? s : NULL;
}

static void check_common(const drive_check *c, const char *what)
{
    printf("%s: max ||n| - 1| = %.2e, min hemisphere margin %.6f, max |s| = %.6e m, max |xi_t| = %.6e m\n", what,
           c->max_unit_err, c->min_hemi, c->max_s, c->max_xi);
    CHECK(!c->bad);
    CHECK(c->max_unit_err < 1e-12);
    CHECK(c->min_hemi > 0.99); /* every tilt below 8.2 degrees (xi_crit/r1 + s_crit/(2 r1) = 0.0102 rad) */
}

/* One partial set: the spring that is on is sliding (sliding = 1) or
 * rolling.  Phase 1 drives the free mode past 90 degrees per pointer,
 * phase 2 drives the spring past its limit (see the header). */
static void free_mode_past_90_degrees(int sliding)
{
    dust_pair_constants pc = pu_ice_pc();
    dust_sim *s = pair_sim(sliding ? "wada" : "none", sliding ? "none" : "wada");
    CHECK(s != NULL);
    if (!s)
        return;
    const double dt = dust_sim_dt(s);
    const int N1 = 100000, N2 = sliding ? 100000 : 200000;
    /* phase 1, the free mode: gear mode (pure rolling), each pointer 100 degrees; or co-rotation (pure
     * slip), each sphere 200 degrees */
    double om1 = (sliding ? 100.0 : 200.0) * PU_PI / 180.0 / (N1 * dt);
    double wi[3] = {0, 0, om1}, wj[3] = {0, 0, sliding ? -om1 : om1};
    drive_check c = {0.0, 1.0, 0.0, 0.0, 0};
    drive(s, wi, wj, N1, &c);
    dust_counters c1;
    dust_sim_counters(s, &c1);
    double spring1 = sliding ? c.max_s : c.max_xi;
    /* phase 2, the spring: co-rotation through a slip L = 20 s_crit (slip rate (r_i + r_j) omega), or gear
     * mode through a relative rotation of pi/2 (as test_rolling.c) */
    const double L = 20.0 * pc.s_crit;
    double om2 = sliding ? L / (pc.ri + pc.rj) / (N2 * dt) : 0.5 * PU_PI / (2.0 * N2 * dt);
    double wi2[3] = {0, 0, om2}, wj2[3] = {0, 0, sliding ? om2 : -om2};
    dust_energy e1, e2;
    dust_sim_energy(s, &e1);
    drive(s, wi2, wj2, N2, &c);
    dust_sim_energy(s, &e2);
    dust_counters c2;
    dust_sim_counters(s, &c2);
    check_common(&c, sliding ? "sliding on, rolling off" : "rolling on, sliding off");
    double diss = sliding ? e2.inel_sliding - e1.inel_sliding : e2.inel_rolling - e1.inel_rolling;
    double diss_exp = sliding ? pc.ks * pc.s_crit * (L - pc.s_crit)
                              : pc.kr * pc.xi_crit * (PU_PI * pc.R / 2.0 - pc.xi_crit);
    double stored = sliding ? e2.u_sliding : e2.u_rolling;
    double stored_exp = sliding ? 0.5 * pc.ks * pc.s_crit * pc.s_crit : 0.5 * pc.kr * pc.xi_crit * pc.xi_crit;
    int64_t n_spring = sliding ? c2.inel_sliding - c1.inel_sliding : c2.inel_rolling - c1.inel_rolling;
    printf("  phase 1 (free %s past 90 degrees): spring displacement %.3e m; phase 2: %lld corrections, "
           "dissipated %.6e J (expected %.6e), stored %.6e J (expected %.6e)\n",
           sliding ? "rolling" : "slip", spring1, (long long)n_spring, diss, diss_exp, stored, stored_exp);
    /* the free displacement held at its limit, the spring's at its own */
    CHECK(c.max_xi <= pc.xi_crit * (1.0 + 1e-9));
    CHECK(c.max_s <= pc.s_crit * (1.0 + 1e-9));
    CHECK(spring1 < 1e-6 * (sliding ? pc.s_crit : pc.xi_crit)); /* the free drive does not load the spring */
    CHECK((sliding ? c1.inel_sliding : c1.inel_rolling) == 0);
    if (sliding)
        CHECK(c2.inel_rolling == 0 && e2.inel_rolling == 0.0 && e2.u_rolling == 0.0);
    else
        CHECK(c2.inel_sliding == 0 && e2.inel_sliding == 0.0 && e2.u_sliding == 0.0);
    CHECK(n_spring > N2 / 2);
    CHECK_CLOSE(diss, diss_exp, 1e-3);
    CHECK_CLOSE(stored, stored_exp, 1e-3);
    dust_sim_destroy(&s);
}

TEST(sliding_on_rolling_off_past_90_degrees)
{
    free_mode_past_90_degrees(1);
}

TEST(rolling_on_sliding_off_past_90_degrees)
{
    free_mode_past_90_degrees(0);
}

/* A material whose limits allow |tau'| >= 1 cannot be rebuilt (§8): refused
 * with a message naming the field, whenever pointers exist; accepted when
 * neither sliding nor rolling is on (no pointers). */
TEST(tilt_bound_refused)
{
    dust_pair_constants pc = pu_ice_pc();
    const char *modes[3][2] = {{"wada", "wada"}, {"wada", "none"}, {"none", "none"}};
    for (int m = 0; m < 3; m++) {
        dust_system sys;
        CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) == 0);
        sys.materials[0].critical_rolling_displacement = 0.999 * sys.materials[0].radius;
        dust_effects e = pu_effects("none", 0.0);
        snprintf(e.name[DUST_KIND_SLIDING], DUST_EFFECT_NAME_MAX, "%s", modes[m][0]);
        snprintf(e.name[DUST_KIND_ROLLING], DUST_EFFECT_NAME_MAX, "%s", modes[m][1]);
        dust_sim_params p;
        memset(&p, 0, sizeof p);
        p.effects = e;
        p.time_step = 0.02;
        char err[512] = "";
        dust_sim *s = NULL;
        dust_status st = dust_sim_new(&s, &sys, &p, err, sizeof err);
        dust_system_free(&sys);
        printf("sliding %s, rolling %s, xi_crit = 0.999 r1: %s%s%s\n", modes[m][0], modes[m][1], dust_strerror(st),
               err[0] ? ": " : "", err);
        if (m < 2) {
            CHECK(st == DUST_EINVAL && s == NULL);
            CHECK(strstr(err, "critical_rolling_displacement") != NULL);
        } else {
            CHECK(st == DUST_OK);
        }
        dust_sim_destroy(&s);
    }
}

int main(void)
{
    RUN(tilt_bound_refused);
    RUN(sliding_on_rolling_off_past_90_degrees);
    RUN(rolling_on_sliding_off_past_90_degrees);
    return test_summary();
}
