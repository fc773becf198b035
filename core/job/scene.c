/*
 * scene.c -- scene defaults, resolution and physics checks (docs/model.md §10,
 * §14-16; the field meanings are documented in dust.h).
 *
 * dust_scene_default: ice (§2), the full Wada model without damping, a pair
 * scene; every "NaN = default" field unset, when_decided true, collision seed
 * 1, aggregate method "cpe" with radius_over_r1 = 10, filling factor 0.4,
 * equilibrium spacing and no coordination target, the scene's material;
 * sub-step contact creation (DUST_CREATION_SUBSTEP).
 * The caller fills in at least the setup's relative velocity.
 *
 * The unit material (dust_scene_unit_material) is the target's material in
 * a collision and the scene's in a pair scene: it is the engine's
 * materials[0], whose t_c is the time unit.
 *
 * dust_scene_resolve fills the defaults, with r1 the unit material's radius,
 * t_c = dust_time_unit(unit material) (§10) and v the relative velocity:
 *     time_step h       0.05                      (dt = h t_c)
 *     pair.gap          v dt (10 + 1/2)           (touching at mid-step, §13.3)
 *     collision.gap     0.5 r1                    (§15)
 *     T_R               R_agg / v (collision, R_agg of the target:
 *                       radius_over_r1 r1 for cpe, the expected R_c for
 *                       bpca and bcca, dust_aggregate_radius_estimate;
 *                       for a file aggregate, whose size is unknown before
 *                       it is read, the floor below), r1 / v (pair)  (§16)
 *     t_touch           gap / v
 *     stop.max_time     t_touch + 10 T_R
 *     stop.check_interval 0.01 T_R
 *     stop.min_time     t_touch + 2 T_R
 *     stop.quiet_window 0.5 T_R
 *     stop.separation_gap 0.5 r1
 *     stop.stretch_tolerance 0.05 r1
 *     stop.dissipation_rate 0.05 (E_kin(0) per T_R)
 * and checks the ranges: the materials (dust_material_check) and effects
 * (dust_effects_check), velocities > 0 and finite, gaps >= 0, each
 * aggregate against its method (dust_aggregate_check: for cpe also that N
 * fits in the lattice), times > 0 (min_time and quiet_window >= 0), and
 * 0 < h <= dust_stability_limit over every material pair of the scene
 * (DUST_ESTABILITY beyond it).  Set fields are never changed, so resolving
 * twice is a no-op.  A collision whose target is read from a file
 * ("file") and has no crossing_radius is resolved but for crossing_radius
 * and the stop defaults that follow from T_R: dust_scene_resolve_loaded,
 * given the particle set, fills them (dust_job_new_loaded does).
 * Units SI; the time step in units of t_c.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "aggregates/cpe.h"

/* The default step and creation scheme are chosen from the measured
 * accuracy-cost table (docs/accuracy.md, bench/accuracy.sh): the largest h
 * at which the worst-phase sticking-threshold error stays under 1 %
 * (undamped and damped) and aggregate outcome classes agree with h = 0.005
 * in at least 95 % of the runs.  With sub-step creation that is h = 0.05
 * (boundary creation: 0.02, at 2.2 times the cost). */
#define SCENE_DEFAULT_H 0.05
#define SCENE_DEFAULT_CREATION DUST_CREATION_SUBSTEP

/* The stronger stopping rule's thresholds (dust_stop; chosen in
 * docs/stopping.md): the stretch tolerance in units of r1 and the
 * dissipation rate in E_kin(0) per T_R. */
#define SCENE_DEFAULT_STRETCH 0.05
#define SCENE_DEFAULT_DISSIPATION 0.05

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
    sc.collision.crossing_radius = NAN;
    sc.collision.seed = 1;
    sc.collision.aggregate.radius_over_r1 = 10.0;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.collision.aggregate.spacing = DUST_SPACING_EQUILIBRIUM;
    sc.collision.aggregate.coordination_number = NAN;
    sc.collision.aggregate.contact_tolerance = NAN;
    sc.collision.aggregate.wall_speed = NAN; /* compressed: DUST_COMPRESS_WALL_SPEED */
    snprintf(sc.collision.aggregate.method, sizeof sc.collision.aggregate.method, "%s", "cpe");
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
    sc.stop.stretch_tolerance = NAN;
    sc.stop.dissipation_rate = NAN;
    sc.stop.events = DUST_EVENTS_ALL;
    return sc;
}

const dust_aggregate_params *dust_scene_aggregate(const dust_scene *sc, int which)
{
    return (which == 1 && sc->collision.projectile_differs) ? &sc->collision.projectile : &sc->collision.aggregate;
}

const dust_material *dust_scene_aggregate_material(const dust_scene *sc, int which)
{
    const dust_aggregate_params *p = dust_scene_aggregate(sc, which);
    return p->material_set ? &p->material : &sc->material;
}

const dust_material *dust_scene_unit_material(const dust_scene *sc)
{
    return sc->kind == DUST_SETUP_COLLISION ? dust_scene_aggregate_material(sc, 0) : &sc->material;
}

double dust_scene_particle_estimate(const dust_scene *sc)
{
    return dust_scene_particle_estimate_files(sc, NULL);
}

double dust_scene_particle_estimate_files(const dust_scene *sc, const double file_n[2])
{
    if (sc->kind != DUST_SETUP_COLLISION)
        return 2.0;
    double n = 0.0;
    for (int k = 0; k < 2; k++) {
        const dust_aggregate_params *p = dust_scene_aggregate(sc, k);
        if (dust_aggregate_needs_file(p)) {
            /* a projectile that is the target again brings the target's N */
            double f = file_n != NULL ? file_n[sc->collision.projectile_differs ? k : 0] : NAN;
            if (isfinite(f) && f > 0)
                n += f;
            continue;
        }
        if (strcmp(p->method, "bpca") == 0 || strcmp(p->method, "bcca") == 0)
            n += (double)p->n_particles;
        else if (strcmp(p->method, "compressed") == 0)
            n += (double)p->from_n_particles;
        else
            n += (double)dust_cpe_target_n(p);
    }
    return n;
}

static double scene_velocity(const dust_scene *sc)
{
    return sc->kind == DUST_SETUP_COLLISION ? sc->collision.relative_velocity : sc->pair.relative_velocity;
}

/* The gap in use: the set value, or its default. */
static double scene_gap(const dust_scene *sc)
{
    if (sc->kind == DUST_SETUP_COLLISION)
        return isnan(sc->collision.gap) ? 0.5 * dust_scene_unit_material(sc)->radius : sc->collision.gap;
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

/* The crossing radius in use: the set value, or the target's radius. */
static double scene_crossing_radius(const dust_scene *sc)
{
    if (!isnan(sc->collision.crossing_radius))
        return sc->collision.crossing_radius;
    return dust_aggregate_radius_estimate(&sc->collision.aggregate, dust_scene_unit_material(sc)->radius);
}

double dust_scene_crossing_time(const dust_scene *sc)
{
    double v = scene_velocity(sc);
    const dust_material *m = dust_scene_unit_material(sc);
    double tr = (sc->kind == DUST_SETUP_COLLISION) ? scene_crossing_radius(sc) / v : m->radius / v;
    double floor_tr = SCENE_MIN_CROSSING * dust_time_unit(m);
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
    if (coll) {
        for (int k = 0; k < 2; k++) {
            const dust_aggregate_params *p = dust_scene_aggregate(sc, k);
            if (p->material_set && (st = dust_material_check(&p->material,
                                                             k == 0 ? "setup.aggregate.material"
                                                                    : "setup.projectile.material",
                                                             err, errlen)) != DUST_OK)
                return st;
        }
    }
    const dust_material *unit = dust_scene_unit_material(sc);
    const double r1 = unit->radius;

    /* Time step and its stability limit (over the materials the scene
     * names; a file aggregate may add radii, which the engine checks
     * again). */
    if (isnan(sc->time_step))
        sc->time_step = SCENE_DEFAULT_H;
    st = scene_positive(sc->time_step, "time_step", err, errlen);
    if (st != DUST_OK)
        return st;
    dust_system probe;
    memset(&probe, 0, sizeof probe);
    probe.n_materials = 1;
    probe.materials[0] = *unit;
    if (coll) {
        const dust_material *mb = dust_scene_aggregate_material(sc, 1);
        if (memcmp(mb, unit, sizeof *mb) != 0)
            probe.materials[probe.n_materials++] = *mb;
    }
    double limit = dust_stability_limit(&probe, &sc->effects);
    if (!(sc->time_step <= limit)) {
        if (err)
            snprintf(err, errlen, "time_step %g t_c exceeds the stability limit %.3g t_c for these effects",
                     sc->time_step, limit);
        return DUST_ESTABILITY;
    }
    const double dt = sc->time_step * dust_time_unit(unit);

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
        if (st == DUST_OK && isnan(cs->crossing_radius) && !dust_aggregate_needs_file(&cs->aggregate))
            cs->crossing_radius = scene_crossing_radius(sc);
        if (st == DUST_OK && !isnan(cs->crossing_radius))
            st = scene_positive(cs->crossing_radius, "setup.crossing_radius", err, errlen);
        if (st == DUST_OK)
            st = dust_aggregate_check(&cs->aggregate, dust_scene_aggregate_material(sc, 0), "setup.aggregate", err,
                                      errlen);
        if (st == DUST_OK && cs->projectile_differs)
            st = dust_aggregate_check(&cs->projectile, dust_scene_aggregate_material(sc, 1), "setup.projectile",
                                      err, errlen);
        if (st != DUST_OK)
            return st;
        /* the compressed method's wall speed, recorded in the resolved scene */
        for (int k = 0; k < 2; k++) {
            dust_aggregate_params *ap = k == 0 ? &cs->aggregate : &cs->projectile;
            if (strcmp(ap->method, "compressed") == 0 && !(ap->wall_speed > 0.0))
                ap->wall_speed = DUST_COMPRESS_WALL_SPEED;
        }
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

    /* Stopping rule (§16).  A target read from a file has no T_R until it
     * is read (crossing_radius NaN): its T_R defaults stay unset here and
     * dust_scene_resolve_loaded fills them; set values are checked now. */
    const bool t_r_known = !coll || !isnan(sc->collision.crossing_radius);
    const double t_r = t_r_known ? dust_scene_crossing_time(sc) : NAN;
    const double t_touch = dust_scene_touch_time(sc);
    dust_stop *sp = &sc->stop;
    if (isnan(sp->max_time) && t_r_known)
        sp->max_time = t_touch + 10.0 * t_r;
    if (isnan(sp->check_interval) && t_r_known)
        sp->check_interval = 0.01 * t_r;
    if (isnan(sp->min_time) && t_r_known)
        sp->min_time = t_touch + 2.0 * t_r;
    if (isnan(sp->quiet_window) && t_r_known)
        sp->quiet_window = 0.5 * t_r;
    if (isnan(sp->separation_gap))
        sp->separation_gap = 0.5 * r1;
    if (isnan(sp->stretch_tolerance))
        sp->stretch_tolerance = SCENE_DEFAULT_STRETCH * r1;
    if (isnan(sp->dissipation_rate))
        sp->dissipation_rate = SCENE_DEFAULT_DISSIPATION;
    st = isnan(sp->max_time) ? DUST_OK : scene_positive(sp->max_time, "stop.max_time", err, errlen);
    if (st == DUST_OK && !isnan(sp->check_interval))
        st = scene_positive(sp->check_interval, "stop.check_interval", err, errlen);
    if (st == DUST_OK && !isnan(sp->min_time))
        st = scene_nonnegative(sp->min_time, "stop.min_time", err, errlen);
    if (st == DUST_OK && !isnan(sp->quiet_window))
        st = scene_nonnegative(sp->quiet_window, "stop.quiet_window", err, errlen);
    if (st == DUST_OK)
        st = scene_nonnegative(sp->separation_gap, "stop.separation_gap", err, errlen);
    if (st == DUST_OK)
        st = scene_nonnegative(sp->stretch_tolerance, "stop.stretch_tolerance", err, errlen);
    if (st == DUST_OK)
        st = scene_nonnegative(sp->dissipation_rate, "stop.dissipation_rate", err, errlen);
    if (st != DUST_OK)
        return st;
    if (sp->events != DUST_EVENTS_ALL && sp->events != DUST_EVENTS_OUTCOME) {
        if (err)
            snprintf(err, errlen, "stop.events: must be \"all\" or \"outcome\", got %d", (int)sp->events);
        return DUST_EINVAL;
    }
    if (!isnan(sp->max_time) && sp->max_time / dt > 1e15) {
        if (err)
            snprintf(err, errlen, "stop.max_time %g s is %g steps of %g s: too many", sp->max_time,
                     sp->max_time / dt, dt);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

dust_status dust_scene_resolve_loaded(dust_scene *sc, const dust_particle_set *const loaded[2], char *err,
                                      size_t errlen)
{
    if (sc != NULL && sc->kind == DUST_SETUP_COLLISION && isnan(sc->collision.crossing_radius) &&
        dust_aggregate_needs_file(&sc->collision.aggregate) && loaded != NULL && loaded[0] != NULL) {
        dust_rng rng;
        dust_rng_seed(&rng, sc->collision.seed, 0);
        dust_system a;
        dust_aggregate_report rep;
        dust_status st = dust_aggregate_build(&sc->collision.aggregate, dust_scene_aggregate_material(sc, 0),
                                              loaded[0], &rng, &a, &rep, err, errlen);
        if (st != DUST_OK) {
            if (err) {
                char sub[512];
                snprintf(sub, sizeof sub, "%s", err);
                snprintf(err, errlen, "target (setup.aggregate): %s", sub);
            }
            return st;
        }
        double r0 = a.materials[0].radius;
        dust_system_free(&a);
        /* one grain has R_c = 0: its radius then */
        sc->collision.crossing_radius = rep.characteristic_radius > 0.0 ? rep.characteristic_radius : r0;
    }
    return dust_scene_resolve(sc, err, errlen);
}
