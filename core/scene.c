/*
 * scene.c -- scene defaults, resolution and physics checks (physics.md §10,
 * §14-16; the field meanings are documented in dust.h).
 *
 * dust_scene_default: ice (§2), the full Wada model without damping, a pair
 * scene; every "NaN = default" field unset, when_decided true, collision seed
 * 1, aggregate radius_over_r1 = 10, filling factor 0.4, equilibrium spacing,
 * sub-step contact creation (DUST_CREATION_SUBSTEP).
 * The caller fills in at least the setup's relative velocity.
 *
 * dust_scene_resolve fills the defaults, with r1 the material radius,
 * t_c = dust_time_unit(material) (§10) and v the relative velocity:
 *     time_step h       0.05                      (dt = h t_c)
 *     pair.gap          v dt (10 + 1/2)           (touching at mid-step, §13.3)
 *     collision.gap     0.5 r1                    (§15)
 *     T_R               R_agg / v (collision, R_agg = radius_over_r1 r1 of the
 *                       target), r1 / v (pair)    (§16)
 *     t_touch           gap / v
 *     stop.max_time     t_touch + 10 T_R
 *     stop.check_interval 0.01 T_R
 *     stop.min_time     t_touch + 2 T_R
 *     stop.quiet_window 0.5 T_R
 *     stop.separation_gap 0.5 r1
 * and checks the ranges: the material (dust_material_check) and effects
 * (dust_effects_check), velocities > 0 and finite, gaps >= 0, the CPE
 * parameters (and that N fits in the lattice), times > 0 (min_time and
 * quiet_window >= 0), and 0 < h <= dust_stability_limit (DUST_ESTABILITY
 * beyond it).  Set fields are never changed, so resolving twice is a no-op.
 * Units SI; the time step in units of t_c.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "job_internal.h"

/* The default step and creation scheme are chosen from the measured
 * accuracy-cost table (docs/accuracy.md, bench/accuracy.sh): the largest h
 * at which the worst-phase sticking-threshold error stays under 1 %
 * (undamped and damped) and aggregate outcome classes agree with h = 0.005
 * in at least 95 % of the runs.  With sub-step creation that is h = 0.05
 * (boundary creation: 0.02, at 2.2 times the cost). */
#define SCENE_DEFAULT_H 0.05
#define SCENE_DEFAULT_CREATION DUST_CREATION_SUBSTEP

dust_scene dust_scene_default(void)
{
    dust_scene sc;
    memset(&sc, 0, sizeof sc);
    sc.material = dust_material_ice();
    snprintf(sc.material_name, sizeof sc.material_name, "%s", "ice");
    sc.effects = dust_effects_default();
    sc.kind = DUST_SETUP_PAIR;

    sc.pair.relative_velocity = NAN;
    sc.pair.gap = NAN;
    sc.pair.offset = 0.0;

    sc.collision.relative_velocity = NAN;
    sc.collision.impact_parameter = 0.0;
    sc.collision.gap = NAN;
    sc.collision.seed = 1;
    sc.collision.aggregate.radius_over_r1 = 10.0;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.collision.aggregate.spacing = DUST_SPACING_EQUILIBRIUM;
    sc.collision.projectile_differs = false;
    sc.collision.projectile = sc.collision.aggregate;

    sc.time_step = NAN;
    sc.creation = SCENE_DEFAULT_CREATION;
    sc.stop.max_time = NAN;
    sc.stop.when_decided = true;
    sc.stop.check_interval = NAN;
    sc.stop.min_time = NAN;
    sc.stop.quiet_window = NAN;
    sc.stop.separation_gap = NAN;
    return sc;
}

static double scene_velocity(const dust_scene *sc)
{
    return sc->kind == DUST_SETUP_COLLISION ? sc->collision.relative_velocity : sc->pair.relative_velocity;
}

/* The gap in use: the set value, or its default. */
static double scene_gap(const dust_scene *sc)
{
    if (sc->kind == DUST_SETUP_COLLISION)
        return isnan(sc->collision.gap) ? 0.5 * sc->material.radius : sc->collision.gap;
    if (!isnan(sc->pair.gap))
        return sc->pair.gap;
    double h = isnan(sc->time_step) ? SCENE_DEFAULT_H : sc->time_step;
    return sc->pair.relative_velocity * h * dust_time_unit(&sc->material) * 10.5;
}

/* T_R = R_agg / v (r1 / v for a pair), but at least SCENE_MIN_CROSSING t_c:
 * at extreme speeds R/v is a few steps, shorter than one contact lasts
 * (the normal period is 4.5 t_c), and the stopping windows derived from it
 * would decide before the contact has played out. */
#define SCENE_MIN_CROSSING 10.0

double dust_scene_crossing_time(const dust_scene *sc)
{
    double v = scene_velocity(sc);
    double tr = (sc->kind == DUST_SETUP_COLLISION) ? sc->collision.aggregate.radius_over_r1 * sc->material.radius / v
                                                   : sc->material.radius / v;
    double floor_tr = SCENE_MIN_CROSSING * dust_time_unit(&sc->material);
    return tr > floor_tr ? tr : floor_tr;
}

double dust_scene_touch_time(const dust_scene *sc)
{
    return scene_gap(sc) / scene_velocity(sc);
}

static dust_status scene_positive(double x, const char *name, char *err, size_t errlen)
{
    if (x > 0.0 && isfinite(x))
        return DUST_OK;
    if (err)
        snprintf(err, errlen, "%s must be > 0 and finite, got %g", name, x);
    return DUST_EINVAL;
}

static dust_status scene_nonnegative(double x, const char *name, char *err, size_t errlen)
{
    if (x >= 0.0 && isfinite(x))
        return DUST_OK;
    if (err)
        snprintf(err, errlen, "%s must be >= 0 and finite, got %g", name, x);
    return DUST_EINVAL;
}

static dust_status scene_finite(double x, const char *name, char *err, size_t errlen)
{
    if (isfinite(x))
        return DUST_OK;
    if (err)
        snprintf(err, errlen, "%s must be finite, got %g", name, x);
    return DUST_EINVAL;
}

static dust_status scene_check_cpe(const dust_cpe_params *p, const dust_material *m, const char *path, char *err,
                                   size_t errlen)
{
    dust_status st = dust_cpe_params_check(p, path, err, errlen);
    if (st != DUST_OK)
        return st;
    size_t sites = dust_cpe_count_sites(p, m);
    int64_t n = dust_cpe_target_n(p);
    if ((uint64_t)n > (uint64_t)sites) {
        if (err)
            snprintf(err, errlen,
                     "%s.filling_factor %g is too large for radius_over_r1 %g: N = %lld exceeds the %zu "
                     "lattice sites",
                     path, p->filling_factor, p->radius_over_r1, (long long)n, sites);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

dust_status dust_scene_resolve(dust_scene *sc, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!sc) {
        if (err)
            snprintf(err, errlen, "dust_scene_resolve: NULL scene");
        return DUST_EINVAL;
    }
    dust_status st = dust_material_check(&sc->material, "material", err, errlen);
    if (st != DUST_OK)
        return st;
    st = dust_effects_check(&sc->effects, err, errlen);
    if (st != DUST_OK)
        return st;
    if (sc->kind != DUST_SETUP_PAIR && sc->kind != DUST_SETUP_COLLISION) {
        if (err)
            snprintf(err, errlen, "setup.kind must be pair (0) or collision (1), got %d", (int)sc->kind);
        return DUST_EINVAL;
    }
    if (!dust_engine_name(sc->engine)) {
        if (err && errlen)
            snprintf(err, errlen, "engine must be cpu, cuda or gpu-host, got %d", (int)sc->engine);
        return DUST_EINVAL;
    }
    if (sc->creation != DUST_CREATION_BOUNDARY && sc->creation != DUST_CREATION_SUBSTEP) {
        if (err)
            snprintf(err, errlen, "contact_creation must be boundary (0) or substep (1), got %d", (int)sc->creation);
        return DUST_EINVAL;
    }
    const bool coll = sc->kind == DUST_SETUP_COLLISION;
    const double r1 = sc->material.radius;

    /* Time step and its stability limit. */
    if (isnan(sc->time_step))
        sc->time_step = SCENE_DEFAULT_H;
    st = scene_positive(sc->time_step, "time_step", err, errlen);
    if (st != DUST_OK)
        return st;
    dust_system probe;
    memset(&probe, 0, sizeof probe);
    probe.n_materials = 1;
    probe.materials[0] = sc->material;
    double limit = dust_stability_limit(&probe, &sc->effects);
    if (!(sc->time_step <= limit)) {
        if (err)
            snprintf(err, errlen, "time_step %g t_c exceeds the stability limit %.3g t_c for these effects",
                     sc->time_step, limit);
        return DUST_ESTABILITY;
    }
    const double dt = sc->time_step * dust_time_unit(&sc->material);

    /* The set-up. */
    if (coll) {
        dust_collision_setup *cs = &sc->collision;
        st = scene_positive(cs->relative_velocity, "setup.relative_velocity", err, errlen);
        if (st == DUST_OK)
            st = scene_finite(cs->impact_parameter, "setup.impact_parameter", err, errlen);
        if (st != DUST_OK)
            return st;
        if (isnan(cs->gap))
            cs->gap = 0.5 * r1;
        st = scene_nonnegative(cs->gap, "setup.gap", err, errlen);
        if (st == DUST_OK)
            st = scene_check_cpe(&cs->aggregate, &sc->material, "setup.aggregate", err, errlen);
        if (st == DUST_OK && cs->projectile_differs)
            st = scene_check_cpe(&cs->projectile, &sc->material, "setup.projectile", err, errlen);
        if (st != DUST_OK)
            return st;
    } else {
        dust_pair_setup *ps = &sc->pair;
        st = scene_positive(ps->relative_velocity, "setup.relative_velocity", err, errlen);
        if (st == DUST_OK)
            st = scene_finite(ps->offset, "setup.offset", err, errlen);
        for (int d = 0; d < 3 && st == DUST_OK; d++) {
            st = scene_finite(ps->spin_i[d], "setup.spin_i", err, errlen);
            if (st == DUST_OK)
                st = scene_finite(ps->spin_j[d], "setup.spin_j", err, errlen);
        }
        if (st != DUST_OK)
            return st;
        if (isnan(ps->gap))
            ps->gap = ps->relative_velocity * dt * 10.5;
        st = scene_nonnegative(ps->gap, "setup.gap", err, errlen);
        if (st != DUST_OK)
            return st;
    }

    /* Stopping rule (§16). */
    const double t_r = dust_scene_crossing_time(sc);
    const double t_touch = dust_scene_touch_time(sc);
    dust_stop *sp = &sc->stop;
    if (isnan(sp->max_time))
        sp->max_time = t_touch + 10.0 * t_r;
    if (isnan(sp->check_interval))
        sp->check_interval = 0.01 * t_r;
    if (isnan(sp->min_time))
        sp->min_time = t_touch + 2.0 * t_r;
    if (isnan(sp->quiet_window))
        sp->quiet_window = 0.5 * t_r;
    if (isnan(sp->separation_gap))
        sp->separation_gap = 0.5 * r1;
    st = scene_positive(sp->max_time, "stop.max_time", err, errlen);
    if (st == DUST_OK)
        st = scene_positive(sp->check_interval, "stop.check_interval", err, errlen);
    if (st == DUST_OK)
        st = scene_nonnegative(sp->min_time, "stop.min_time", err, errlen);
    if (st == DUST_OK)
        st = scene_nonnegative(sp->quiet_window, "stop.quiet_window", err, errlen);
    if (st == DUST_OK)
        st = scene_nonnegative(sp->separation_gap, "stop.separation_gap", err, errlen);
    if (st != DUST_OK)
        return st;
    if (sp->max_time / dt > 1e15) {
        if (err)
            snprintf(err, errlen, "stop.max_time %g s is %g steps of %g s: too many", sp->max_time,
                     sp->max_time / dt, dt);
        return DUST_EINVAL;
    }
    return DUST_OK;
}
