/*
 * test_silicate.c -- the material presets through the scene format and the
 * job (docs/model.md §2, §3, §13.3): a silicate pair sticks below, and bounces
 * above, its analytic sticking velocity.
 *
 * The analytic threshold, derived for any preset: one touch-to-break cycle
 * of an undamped contact loses E = U_N(-delta_c) - U_N(0) = 0.935503 F_c
 * delta_c (§3), so a head-on pair of relative speed v sticks when its
 * relative kinetic energy mu v^2 / 2 <= E, i.e.
 *
 *     v_s = sqrt(2 * 0.935503 F_c delta_c / mu),   mu = m_i m_j/(m_i + m_j),
 *
 * which for equal spheres (mu = m/2) is model.md §13.3's
 * sqrt(4 * 0.935503 F_c delta_c / m).  This test computes it by hand from the
 * preset's constants (the formulas of §2, written out here, not the
 * library's pair constants): silicate r1 = 0.1 um, rho = 2650, E = 54 GPa,
 * nu = 0.17, gamma = 0.025 J/m^2 gives v_s = 0.590 m/s (ice: 5.9545).
 *
 * The threshold is found by bisection over whole jobs (dust_job_new of a
 * "pair" scene with "material": "silicate", default step h = 0.05 with
 * sub-step contact creation, default gap: touching at mid-step).  In units
 * of (delta_c, F_c, t_c) the head-on JKR pair is the same problem for every
 * material, so the accuracy of ice (within 0.05 % at p = 0.5, h <= 0.1:
 * tests/physics/test_headon.c) applies: tolerance 0.1 %.  The same for ice
 * through the same path, and the library's dust_sticking_velocity agrees
 * with the hand formula to 1e-9.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

#define PI 3.14159265358979323846
#define LOSS 0.935503 /* (U_N(-delta_c) - U_N(0)) / (F_c delta_c), docs/model.md §3 */

/* v_s of two equal spheres of m by the formulas of §2 and §3. */
static double v_stick_by_hand(const dust_material *m)
{
    double r = m->radius, R = 0.5 * r;
    double estar = m->youngs_modulus / (2.0 * (1.0 - m->poisson_ratio * m->poisson_ratio));
    double a0 = cbrt(9.0 * PI * m->surface_energy * R * R / estar);
    double dc = a0 * a0 / (2.0 * cbrt(6.0) * R);
    double fc = 3.0 * PI * m->surface_energy * R;
    double mass = (4.0 / 3.0) * PI * m->density * r * r * r;
    return sqrt(4.0 * LOSS * fc * dc / mass);
}

/* Whether a pair of preset `name` at relative speed v sticks (one job). */
static int sticks(const char *name, double v, int *ok)
{
    dust_scene sc = dust_scene_default();
    sc.material = dust_material_preset_find(name)->material;
    snprintf(sc.material_name, sizeof sc.material_name, "%s", name);
    sc.kind = DUST_SETUP_PAIR;
    sc.pair.relative_velocity = v;
    dust_job *j = NULL;
    char err[512];
    *ok = dust_job_new(&j, &sc, 1, err, sizeof err) == DUST_OK;
    if (!*ok) {
        fprintf(stderr, "job: %s\n", err);
        return 0;
    }
    bool fin = false;
    while (*ok && !fin)
        *ok = dust_job_advance(j, -1, &fin, err, sizeof err) == DUST_OK;
    dust_result r;
    int stuck = 0;
    if (*ok && dust_job_result(j, &r, err, sizeof err) == DUST_OK) {
        stuck = r.stuck;
        dust_result_free(&r);
    } else {
        *ok = 0;
    }
    dust_job_destroy(&j);
    return stuck;
}

static double threshold(const char *name, double guess)
{
    double lo = 0.9 * guess, hi = 1.1 * guess;
    int ok = 1;
    if (!sticks(name, lo, &ok) || sticks(name, hi, &ok) || !ok)
        return NAN;
    for (int it = 0; it < 12 && ok; it++) { /* bracket 0.2 v_s wide: resolution 5e-5 v_s */
        double mid = 0.5 * (lo + hi);
        if (sticks(name, mid, &ok))
            lo = mid;
        else
            hi = mid;
    }
    return ok ? 0.5 * (lo + hi) : NAN;
}

TEST(presets_listed_with_sources)
{
    CHECK(dust_material_preset_find("ice") != NULL && dust_material_preset_find("silicate") != NULL);
    const dust_material ice = dust_material_ice();
    CHECK(dust_material_is_preset(&ice, dust_material_preset_find("ice")));
    for (int i = 0; dust_material_preset_at(i) != NULL; i++) {
        const dust_material_preset *p = dust_material_preset_at(i);
        CHECK(strlen(p->name) < DUST_MATERIAL_NAME_MAX && strlen(p->source) > 10);
        CHECK(dust_material_check(&p->material, p->name, NULL, 0) == DUST_OK);
        CHECK_CLOSE(dust_sticking_velocity(&p->material, &p->material), v_stick_by_hand(&p->material), 1e-6);
    }
    CHECK(dust_material_preset_find("granite") == NULL);
}

TEST(silicate_pair_sticks_at_its_analytic_velocity)
{
    const dust_material *sil = &dust_material_preset_find("silicate")->material;
    double vs = v_stick_by_hand(sil);
    double v = threshold("silicate", vs);
    printf("silicate pair: threshold %.6f m/s, analytic %.6f m/s (%+.4f%%)\n", v, vs, 100.0 * (v / vs - 1.0));
    CHECK_CLOSE(v, vs, 1e-3);
    CHECK_CLOSE(vs, 0.58999, 1e-4); /* the number docs/materials.md lists */
    /* the general form with unequal masses reduces to it for equal spheres */
    dust_pair_constants pc;
    dust_pair_constants_compute(sil, sil, &pc);
    CHECK_CLOSE(sqrt(2.0 * dust_touch_break_loss(sil, sil) / pc.mu), vs, 1e-6);
}

TEST(ice_pair_through_the_same_path)
{
    double vs = v_stick_by_hand(&dust_material_preset_find("ice")->material);
    double v = threshold("ice", vs);
    printf("ice pair: threshold %.6f m/s, analytic %.6f m/s (%+.4f%%)\n", v, vs, 100.0 * (v / vs - 1.0));
    CHECK_CLOSE(vs, 5.9545, 1e-4);
    CHECK_CLOSE(v, vs, 1e-3);
}

TEST(unlike_pair_sticking_velocity)
{
    /* ice on silicate: mu and the mixed constants of §2 (gamma_ij = sqrt(gamma_i gamma_j)) */
    const dust_material *a = &dust_material_preset_find("ice")->material;
    const dust_material *b = &dust_material_preset_find("silicate")->material;
    double ri = a->radius, rj = b->radius, R = ri * rj / (ri + rj);
    double estar = 1.0 / ((1 - a->poisson_ratio * a->poisson_ratio) / a->youngs_modulus +
                          (1 - b->poisson_ratio * b->poisson_ratio) / b->youngs_modulus);
    double gamma = sqrt(a->surface_energy * b->surface_energy);
    double a0 = cbrt(9.0 * PI * gamma * R * R / estar), dc = a0 * a0 / (2.0 * cbrt(6.0) * R);
    double fc = 3.0 * PI * gamma * R;
    double mi = (4.0 / 3.0) * PI * a->density * ri * ri * ri, mj = (4.0 / 3.0) * PI * b->density * rj * rj * rj;
    double mu = mi * mj / (mi + mj);
    CHECK_CLOSE(dust_sticking_velocity(a, b), sqrt(2.0 * LOSS * fc * dc / mu), 1e-6);
}

int main(void)
{
    RUN(presets_listed_with_sources);
    RUN(silicate_pair_sticks_at_its_analytic_velocity);
    RUN(ice_pair_through_the_same_path);
    RUN(unlike_pair_sticking_velocity);
    return test_summary();
}
