/*
 * test_materials.c -- very soft, very stiff and weakly adhesive materials
 * (issue 5 item 4; docs/model.md §2, §3, §10, §13.3).
 *
 * Ice (§2) with Young's modulus times 0.01 (a0 = 0.57 r1, delta_0 =
 * 0.22 r1: huge flat contacts) and times 100 (a0 = 0.027 r1, delta_c =
 * 0.039 nm), and with the surface energy times 0.01 (F_c 100 times weaker).
 * The scene gives the step in units of the material's own t_c, and the
 * dimensionless rolling limit xi_crit/delta_c changes by a factor 20 either
 * way, so each is a genuinely different balance of the springs.
 * Invariants, for each material:
 *   - the two-particle sticking threshold equals sqrt(4 * 0.935503 F_c
 *     delta_c / m) with the material's own F_c, delta_c and m (§13.3: the
 *     head-on JKR problem in units of F_c, delta_c and t_c is the same for
 *     every material, so the ice tolerance applies: within 0.05 % at the
 *     mid-step touching phase, h = 0.02);
 *   - the stability limit obeys the same scaling: the sliding mode 7 k_s/m
 *     in units of t_c is k_s delta_c/F_c * 7, independent of E and gamma
 *     (k_s ~ E^(2/3) gamma^(1/3), delta_c ~ E^(-2/3) gamma^(2/3)), so
 *     h_max = 0.3177 as for ice (1e-9);
 *   - aggregate collisions (R_agg/r1 = 4, full model, for three crossing
 *     times R_agg/v after the touch) at 5 and 15 times the material's
 *     threshold velocity, at h = 0.05: finite state, momentum and angular
 *     momentum to round-off,
 *     no energy from nowhere (stab_util.h bounds, with the material's
 *     F_c delta_c).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "stab_util.h"
#include "testlib.h"

typedef struct mat_case {
    const char *name;
    double e_factor, gamma_factor;
} mat_case;

static const mat_case mats[] = {
    {"soft (E x 0.01)", 0.01, 1.0},
    {"stiff (E x 100)", 100.0, 1.0},
    {"weak adhesion (gamma x 0.01)", 1.0, 0.01},
};

static dust_material make_material(const mat_case *c)
{
    dust_material m = dust_material_ice();
    m.youngs_modulus *= c->e_factor;
    m.surface_energy *= c->gamma_factor;
    return m;
}

static double v_stick(const dust_material *m)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    return sqrt(4.0 * 0.935503 * pc.fc * pc.deltac / pc.mi);
}

TEST(threshold_scales_with_the_material)
{
    for (size_t k = 0; k < sizeof mats / sizeof mats[0]; k++) {
        dust_material m = make_material(&mats[k]);
        double vs = v_stick(&m);
        double got = su_pair_threshold(&m, 0.9 * vs, 1.1 * vs, 0.02, 0.5, DUST_CREATION_BOUNDARY);
        CHECK(isfinite(got));
        printf("%-30s t_c = %.4e s, threshold %.6f m/s (expected %.6f, %+.4f %%)\n", mats[k].name,
               dust_time_unit(&m), got, vs, 100.0 * (got / vs - 1.0));
        CHECK_CLOSE(got, vs, 5e-4);
    }
}

TEST(stability_limit_scales_with_the_material)
{
    for (size_t k = 0; k < sizeof mats / sizeof mats[0]; k++) {
        dust_system sys;
        memset(&sys, 0, sizeof sys);
        sys.n_materials = 1;
        sys.materials[0] = make_material(&mats[k]);
        dust_effects e = dust_effects_default();
        double lim = dust_stability_limit(&sys, &e);
        printf("%-30s h_max = %.6f\n", mats[k].name, lim);
        CHECK_CLOSE(lim, 0.317728, 2e-6);
    }
}

TEST(aggregate_collisions)
{
    for (size_t k = 0; k < sizeof mats / sizeof mats[0]; k++) {
        dust_material m = make_material(&mats[k]);
        const double mult[2] = {5.0, 15.0};
        for (int iv = 0; iv < 2; iv++) {
            double v = mult[iv] * v_stick(&m);
            dust_scene sc = su_collision_scene(4.0, v, 0.0, 11u, 0.05);
            sc.material = m;
            snprintf(sc.material_name, sizeof sc.material_name, "custom");
            /* the collision itself: touch, and three crossing times */
            sc.stop.max_time = dust_scene_touch_time(&sc) + 3.0 * dust_scene_crossing_time(&sc);
            su_watch_result w = su_watch(&sc, DUST_CREATION_BOUNDARY, 100);
            printf("%-30s v = %5.1f v_stick = %.4g m/s: %s (N_lar %zu of %zu), %lld steps, %lld created, %lld "
                   "deleted; fastest %.3f of the bound; |dP| %.1e, |dL| %.1e; E_tot drift %+.4f E_kin(0)\n",
                   mats[k].name, mult[iv], v, w.ok ? dust_outcome_name(w.res.outcome) : "FAILED", w.res.n_largest,
                   w.res.n_total, (long long)w.res.steps, (long long)w.res.counters.created,
                   (long long)w.res.counters.deleted, w.speed_ratio, w.p_err, w.l_err, (w.etot1 - w.etot0) / w.ekin0);
            CHECK(w.ok);
            CHECK(w.finite);
            CHECK(w.p_err < 1e-12);
            CHECK(w.l_err < 1e-11);
            CHECK(w.ekin_excess <= 0.0);
            CHECK(w.speed_ratio <= 1.0);
            if (w.ok)
                dust_result_free(&w.res);
        }
    }
}

int main(void)
{
    RUN(threshold_scales_with_the_material);
    RUN(stability_limit_scales_with_the_material);
    RUN(aggregate_collisions);
    return test_summary();
}
