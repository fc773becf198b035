/*
 * test_step_limit.c -- time steps near the stability limit (issue 5 item 4;
 * docs/model.md §2, §9, §10).
 *
 * The limit is computed from the stiffest linearised mode of one contact
 * among the active effects, times 4 for a fully coordinated site, with the
 * velocity-Verlet condition dt < 2/sqrt(lambda) (docs/model.md §10: about
 * 0.3 t_c in dense regions; core/engine/sim.c documents the model).  Here it is
 * recomputed independently from the §2 pair constants of ice, equal spheres
 * (m, I = 0.4 m r1^2, R = r1/2):
 *     normal    2 k_n/m, divided by (sqrt(1 + zeta^2) - zeta)^2 with damping
 *     sliding   k_s (2/m + 2 r1^2/I) = 7 k_s/m         (slide-and-spin)
 *     rolling   k_r R^2 (2/I) = 1.25 k_r/m;  twisting  k_t (2/I)
 *     h_max = 2/sqrt(4 lambda_max) / t_c
 * which gives 0.3177 for the full model (sliding is the stiffest) and 0.7104
 * for the normal force alone.  Invariants:
 *   - dust_stability_limit equals that number (1e-12) for the full model,
 *     the normal force alone, normal + sliding, and viscous damping with
 *     zeta = 1 (where the damped normal mode becomes the stiffest);
 *   - a step 1 % beyond it is refused, before any work, by every entry
 *     point: dust_scene_resolve, dust_job_new and dust_sim_new, with
 *     DUST_ESTABILITY and a message that states the limit; a step 0.1 %
 *     below is accepted;
 *   - just below (0.98 of the limit) an aggregate collision (R_agg/r1 = 5,
 *     10 m/s, to the end of the stopping rule) runs stably: finite state,
 *     momentum and angular momentum to round-off, and no energy from
 *     nowhere (stab_util.h bound), for the full model and for the normal
 *     force alone.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "stab_util.h"
#include "testlib.h"

typedef struct limit_case {
    const char *name;
    const char *sliding, *rolling, *twisting, *damping;
    double zeta;
} limit_case;

static const limit_case cases[] = {
    {"full model", "wada", "wada", "wada", "none", 0.0},
    {"normal only", "none", "none", "none", "none", 0.0},
    {"normal + sliding", "wada", "none", "none", "none", 0.0},
    {"full model, viscous zeta = 1", "wada", "wada", "wada", "viscous", 1.0},
};

static dust_effects case_effects(const limit_case *c)
{
    dust_effects e = dust_effects_default();
    snprintf(e.name[DUST_KIND_SLIDING], DUST_EFFECT_NAME_MAX, "%s", c->sliding);
    snprintf(e.name[DUST_KIND_ROLLING], DUST_EFFECT_NAME_MAX, "%s", c->rolling);
    snprintf(e.name[DUST_KIND_TWISTING], DUST_EFFECT_NAME_MAX, "%s", c->twisting);
    snprintf(e.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "%s", c->damping);
    e.damping_ratio = c->zeta;
    return e;
}

/* The limit from the §2 constants (see the header). */
static double expected_limit(const limit_case *c)
{
    dust_pair_constants pc = pu_ice_pc();
    double m = pc.mi, I = 0.4 * m * pc.ri * pc.ri;
    double f = sqrt(1.0 + c->zeta * c->zeta) - c->zeta;
    double lam = 2.0 * pc.kn / m / (f * f);
    if (strcmp(c->sliding, "wada") == 0)
        lam = fmax(lam, pc.ks * (2.0 / m + 2.0 * pc.ri * pc.ri / I));
    if (strcmp(c->rolling, "wada") == 0)
        lam = fmax(lam, pc.kr * pc.R * pc.R * 2.0 / I);
    if (strcmp(c->twisting, "wada") == 0)
        lam = fmax(lam, pc.kt * 2.0 / I);
    return 2.0 / sqrt(4.0 * lam) / pu_ice_tc();
}

TEST(limit_from_the_stiffest_mode)
{
    dust_system sys;
    dust_pair_constants pc = pu_ice_pc();
    CHECK(pu_pair_system(&sys, 2.0 * pc.ri - pc.delta0, 0.0, 1) == 0);
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        dust_effects e = case_effects(&cases[k]);
        double got = dust_stability_limit(&sys, &e), want = expected_limit(&cases[k]);
        printf("%-30s h_max = %.6f (expected %.6f)\n", cases[k].name, got, want);
        CHECK_CLOSE(got, want, 1e-12);
    }
    dust_effects e = case_effects(&cases[0]);
    CHECK_CLOSE(dust_stability_limit(&sys, &e), 0.3177, 2e-4);
    e = case_effects(&cases[1]);
    CHECK_CLOSE(dust_stability_limit(&sys, &e), 0.7104, 2e-4);
    dust_system_free(&sys);
}

/* The limit as printed, e.g. "0.318" with %.3g or "0.3177" with %.4g: the
 * message must contain one of them. */
static int names_limit(const char *msg, double limit)
{
    char a[32], b[32];
    snprintf(a, sizeof a, "%.3g", limit);
    snprintf(b, sizeof b, "%.4g", limit);
    return strstr(msg, a) != NULL || strstr(msg, b) != NULL;
}

TEST(beyond_the_limit_is_refused_everywhere)
{
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        double lim = expected_limit(&cases[k]);
        dust_scene sc = su_collision_scene(5.0, 10.0, 0.0, 1u, 1.01 * lim);
        sc.effects = case_effects(&cases[k]);
        char err[512] = "";
        dust_scene r = sc;
        dust_status st = dust_scene_resolve(&r, err, sizeof err);
        printf("%s, h = %.4f: dust_scene_resolve: %s (%s)\n", cases[k].name, sc.time_step, dust_strerror(st), err);
        CHECK(st == DUST_ESTABILITY && names_limit(err, lim) && strstr(err, "stability limit") != NULL);

        dust_job *j = NULL;
        err[0] = '\0';
        st = dust_job_new(&j, &sc, 1, err, sizeof err);
        CHECK(st == DUST_ESTABILITY && j == NULL && names_limit(err, lim));

        dust_system sys;
        CHECK(pu_pair_system(&sys, 2.0 * pu_ice_pc().ri + 1e-9, 1.0, 0) == 0);
        dust_sim_params p;
        memset(&p, 0, sizeof p);
        p.effects = sc.effects;
        p.time_step = 1.01 * lim;
        p.threads = 1;
        dust_sim *s = NULL;
        err[0] = '\0';
        st = dust_sim_new(&s, &sys, &p, err, sizeof err);
        printf("    dust_sim_new: %s (%s)\n", dust_strerror(st), err);
        CHECK(st == DUST_ESTABILITY && s == NULL && names_limit(err, lim));
        p.time_step = 0.999 * lim;
        CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_OK);
        dust_sim_destroy(&s);
        dust_system_free(&sys);

        r = sc;
        r.time_step = 0.999 * lim;
        CHECK(dust_scene_resolve(&r, err, sizeof err) == DUST_OK);
    }
}

TEST(just_below_runs_stably)
{
    const size_t which[2] = {0, 1}; /* full model, normal only */
    for (int k = 0; k < 2; k++) {
        const limit_case *c = &cases[which[k]];
        double h = 0.98 * expected_limit(c);
        dust_scene sc = su_collision_scene(5.0, 10.0, 0.0, 2u, h);
        sc.effects = case_effects(c);
        su_watch_result w = su_watch(&sc, DUST_CREATION_BOUNDARY, 50);
        printf("%s at h = %.4f: %s, %s after %lld steps, %lld created, %lld deleted; fastest %.2f m/s (%.3f of the "
               "bound); |dP| %.1e, |dL| %.1e; E_tot drift %+.3f E_kin(0)\n",
               c->name, h, w.ok ? dust_outcome_name(w.res.outcome) : "FAILED",
               w.ok ? dust_stop_reason_name(w.res.stopped_because) : "-", (long long)w.res.steps,
               (long long)w.res.counters.created, (long long)w.res.counters.deleted, w.vmax, w.speed_ratio, w.p_err,
               w.l_err, (w.etot1 - w.etot0) / w.ekin0);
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

int main(void)
{
    RUN(limit_from_the_stiffest_mode);
    RUN(beyond_the_limit_is_refused_everywhere);
    RUN(just_below_runs_stably);
    return test_summary();
}
