/*
 * test_gpu_engine.c -- the device engine (core/engine/gpu/) against the CPU
 * engine, the reference.
 *
 *   test_gpu_engine [gpu-host | cuda]        (default gpu-host)
 *
 * gpu-host: the device algorithms run serially on the host, compiled by the
 * same compiler as the CPU engine, so every trajectory must be the CPU
 * engine's bit for bit (positions, velocities, spins, forces, torques,
 * contact histories, counters, the booked energies, which the device sums
 * per block of slots in the CPU engine's order).  This runs in
 * every build and proves the neighbour build, the history carried across
 * rebuilds, the reverse index, the gather, the bookings and the
 * host/device synchronisation.
 *
 * cuda: the same cases on a GPU, where sin() (the pointer rotation beyond
 * the range of its series, vec3.h) may differ from the C library's in the
 * last bit, so states are compared to a tolerance over short runs, and the physics checks of docs/model.md are repeated on the
 * device (restitution of a head-on pair, momentum and the energy balance
 * of a cluster, the outcome of a small aggregate collision); plus
 * run-to-run determinism on the device.  Exits 77 (ctest: skipped) with a
 * message when the engine cannot run here (no GPU, or a build without
 * CUDA).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cluster_util.h"
#include "dust.h"
#include "testlib.h"

static dust_engine engine = DUST_ENGINE_GPU_HOST;
static int exact = 1; /* bitwise comparison (gpu-host) or tolerances (cuda) */

static dust_status sim_on(dust_sim **s, const dust_system *sys, const dust_effects *e, double h, dust_engine eng,
                          dust_creation creation)
{
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = *e;
    p.time_step = h;
    p.threads = 1;
    p.engine = eng;
    p.creation = creation;
    char err[256] = "";
    dust_status st = dust_sim_new(s, sys, &p, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "dust_sim_new (%s): %s: %s\n", dust_engine_name(eng), dust_strerror(st), err);
    return st;
}

static int step(dust_sim *s, int64_t n)
{
    char err[256] = "";
    dust_status st = dust_sim_step(s, n, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "dust_sim_step (%s): %s: %s\n", dust_engine_name(dust_sim_engine(s)), dust_strerror(st),
                err);
        return -1;
    }
    return 0;
}

/* Largest |a - b| over n doubles, relative to the largest |b| (0 if equal). */
static double max_rel_diff(const double *a, const double *b, size_t n)
{
    double d = 0.0, sc = 0.0;
    for (size_t k = 0; k < n; k++) {
        d = fmax(d, fabs(a[k] - b[k]));
        sc = fmax(sc, fabs(b[k]));
    }
    return sc > 0.0 ? d / sc : d;
}

/* Compares the state of two simulations: bitwise in exact mode, else the
 * particle state to rtol (relative to each array's largest entry) and the
 * contact lists equal. */
static int same_state(const dust_sim *a, const dust_sim *b, double rtol, const char *what)
{
    int ok = 1;
    size_t n = dust_sim_n(a);
    if (dust_sim_n(b) != n || dust_sim_steps(a) != dust_sim_steps(b)) {
        fprintf(stderr, "%s: different sizes or steps\n", what);
        return 0;
    }
    const double *pa[5] = {dust_sim_positions(a), dust_sim_velocities(a), dust_sim_spins(a), dust_sim_forces(a),
                           dust_sim_torques(a)};
    const double *pb[5] = {dust_sim_positions(b), dust_sim_velocities(b), dust_sim_spins(b), dust_sim_forces(b),
                           dust_sim_torques(b)};
    static const char *names[5] = {"x", "v", "w", "F", "M"};
    for (int q = 0; q < 5; q++) {
        if (exact) {
            if (memcmp(pa[q], pb[q], 3 * n * sizeof(double)) != 0) {
                fprintf(stderr, "%s: %s differs (max rel %.3g)\n", what, names[q], max_rel_diff(pa[q], pb[q], 3 * n));
                ok = 0;
            }
        } else {
            /* positions relative to r1-sized motions: compare displacements */
            double r = max_rel_diff(pa[q], pb[q], 3 * n);
            if (q == 0) {
                double dmax = 0.0;
                for (size_t k = 0; k < 3 * n; k++)
                    dmax = fmax(dmax, fabs(pa[0][k] - pb[0][k]));
                r = dmax / dust_sim_radius(a, 0);
            }
            if (!(r <= rtol)) {
                fprintf(stderr, "%s: %s differs by %.3g > %.3g\n", what, names[q], r, rtol);
                ok = 0;
            }
        }
    }
    dust_counters ca, cb;
    dust_sim_counters(a, &ca);
    dust_sim_counters(b, &cb);
    if (ca.contacts != cb.contacts || ca.created != cb.created || ca.deleted != cb.deleted ||
        (exact && (ca.inel_sliding != cb.inel_sliding || ca.inel_rolling != cb.inel_rolling ||
                   ca.inel_twisting != cb.inel_twisting || ca.nlist_builds != cb.nlist_builds))) {
        fprintf(stderr,
                "%s: counters differ: contacts %lld/%lld created %lld/%lld deleted %lld/%lld inel %lld,%lld,%lld / "
                "%lld,%lld,%lld builds %lld/%lld\n",
                what, (long long)ca.contacts, (long long)cb.contacts, (long long)ca.created, (long long)cb.created,
                (long long)ca.deleted, (long long)cb.deleted, (long long)ca.inel_sliding, (long long)ca.inel_rolling,
                (long long)ca.inel_twisting, (long long)cb.inel_sliding, (long long)cb.inel_rolling,
                (long long)cb.inel_twisting, (long long)ca.nlist_builds, (long long)cb.nlist_builds);
        ok = 0;
    }
    if (exact) {
        /* the contact histories, through the exported states */
        dust_state sa, sb;
        if (dust_sim_export(a, &sa) != DUST_OK || dust_sim_export(b, &sb) != DUST_OK) {
            fprintf(stderr, "%s: export failed\n", what);
            return 0;
        }
        size_t m = sa.n_contacts;
        if (sb.n_contacts != m || memcmp(sa.pairs, sb.pairs, 2 * m * sizeof(int32_t)) != 0 ||
            (sa.sqrt_q && memcmp(sa.sqrt_q, sb.sqrt_q, m * sizeof(double)) != 0) ||
            (sa.ni && (memcmp(sa.ni, sb.ni, 3 * m * sizeof(double)) != 0 ||
                       memcmp(sa.nj, sb.nj, 3 * m * sizeof(double)) != 0)) ||
            (sa.phi && (memcmp(sa.phi, sb.phi, m * sizeof(double)) != 0 ||
                        memcmp(sa.nc_prev, sb.nc_prev, 3 * m * sizeof(double)) != 0)) ||
            (sa.f_damp && memcmp(sa.f_damp, sb.f_damp, m * sizeof(double)) != 0) ||
            memcmp(sa.x_ref, sb.x_ref, 3 * n * sizeof(double)) != 0) {
            fprintf(stderr, "%s: contact histories differ\n", what);
            ok = 0;
        }
        dust_state_free(&sa);
        dust_state_free(&sb);
    }
    /* energies: the booked terms bitwise on the host backend (the CPU's order of sums) */
    dust_energy ea, eb;
    dust_sim_energy(a, &ea);
    dust_sim_energy(b, &eb);
    double scale = fabs(eb.kin_trans) + fabs(eb.kin_rot) + fabs(eb.u_normal) + fabs(eb.formed) + fabs(eb.broken) +
                   fabs(eb.inel_sliding) + fabs(eb.inel_rolling) + fabs(eb.inel_twisting) + fabs(eb.damping) + 1e-300;
    double terms_a[6] = {ea.formed, ea.broken, ea.inel_sliding, ea.inel_rolling, ea.inel_twisting, ea.damping};
    double terms_b[6] = {eb.formed, eb.broken, eb.inel_sliding, eb.inel_rolling, eb.inel_twisting, eb.damping};
    double etol = exact ? 0.0 : fmax(rtol, 1e-12);
    for (int q = 0; q < 6; q++)
        if (exact ? terms_a[q] != terms_b[q] : !(fabs(terms_a[q] - terms_b[q]) <= etol * scale)) {
            fprintf(stderr, "%s: booked energy %d differs: %.17g vs %.17g (scale %.3g)\n", what, q, terms_a[q],
                    terms_b[q], scale);
            ok = 0;
        }
    return ok;
}

/* Two colliding CPE clusters with random motion: contacts are created,
 * break, slide and roll at their limits, and the list is rebuilt. */
static int make_collision(dust_system *sys, double r_over_r1, uint64_t seed, double vrel)
{
    return pu_two_clusters(sys, r_over_r1, seed, 0.5, 2e6, vrel, 0.05e-7);
}

static dust_effects effects_of(int normal, int damping, int sliding, int rolling, int twisting)
{
    dust_effects e = dust_effects_default();
    snprintf(e.name[DUST_KIND_NORMAL], DUST_EFFECT_NAME_MAX, "%s", normal ? "jkr" : "none");
    static const char *dn[3] = {"none", "viscous", "viscoelastic"};
    snprintf(e.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "%s", dn[damping]);
    snprintf(e.name[DUST_KIND_SLIDING], DUST_EFFECT_NAME_MAX, "%s", sliding ? "wada" : "none");
    snprintf(e.name[DUST_KIND_ROLLING], DUST_EFFECT_NAME_MAX, "%s", rolling ? "wada" : "none");
    snprintf(e.name[DUST_KIND_TWISTING], DUST_EFFECT_NAME_MAX, "%s", twisting ? "wada" : "none");
    e.damping_ratio = 0.1;
    e.t_vis = 1e-12;
    return e;
}

/* Every combination of effects: the same trajectory on both engines. */
TEST(every_effect_combination)
{
    dust_system sys;
    CHECK(make_collision(&sys, 3.0, 11u, 30.0) == 0);
    int64_t steps = exact ? 600 : 60;
    int combos = 0;
    for (int nrm = 0; nrm < 2; nrm++)
        for (int dmp = 0; dmp < 3; dmp++)
            for (int sl = 0; sl < 2; sl++)
                for (int ro = 0; ro < 2; ro++)
                    for (int tw = 0; tw < 2; tw++) {
                        dust_effects e = effects_of(nrm, dmp, sl, ro, tw);
                        char err[256];
                        if (dust_effects_check(&e, err, sizeof err) != DUST_OK)
                            continue; /* refused combinations (viscoelastic without jkr) */
                        for (int cr = 0; cr < 2; cr++) {
                            dust_sim *a = NULL, *b = NULL;
                            dust_creation creation = cr ? DUST_CREATION_SUBSTEP : DUST_CREATION_BOUNDARY;
                            if (sim_on(&a, &sys, &e, 0.05, DUST_ENGINE_CPU, creation) ||
                                sim_on(&b, &sys, &e, 0.05, engine, creation)) {
                                CHECK(0);
                                dust_sim_destroy(&a);
                                dust_sim_destroy(&b);
                                continue;
                            }
                            CHECK(step(a, steps) == 0);
                            CHECK(step(b, steps) == 0);
                            char what[192];
                            snprintf(what, sizeof what, "%s/%s/%s/%s/%s/%s", e.name[0], e.name[1], e.name[2],
                                     e.name[3], e.name[4], cr ? "substep" : "boundary");
                            CHECK(same_state(b, a, 1e-8, what));
                            dust_counters c;
                            dust_sim_counters(a, &c);
                            if (nrm && exact)
                                CHECK(c.created > 0 && c.nlist_builds > 1);
                            dust_sim_destroy(&a);
                            dust_sim_destroy(&b);
                            combos++;
                        }
                    }
    CHECK(combos == 2 * (2 * 3 * 8 - 8));
    dust_system_free(&sys);
}

/* The system on the CPU engine and on the tested one, compared after each
 * of `rounds` runs of `steps` steps; the CPU engine's counters into *c. */
static void compare_runs(const dust_system *sys, const dust_effects *e, int rounds, int64_t steps, const char *what,
                         dust_counters *c)
{
    dust_sim *a = NULL, *b = NULL;
    memset(c, 0, sizeof *c);
    CHECK(sim_on(&a, sys, e, 0.05, DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
    CHECK(sim_on(&b, sys, e, 0.05, engine, DUST_CREATION_SUBSTEP) == DUST_OK);
    if (a && b) {
        for (int r = 0; r < rounds; r++) {
            CHECK(step(a, steps) == 0);
            CHECK(step(b, steps) == 0);
            CHECK(same_state(b, a, 1e-8, what));
        }
        dust_sim_counters(a, c);
    }
    dust_sim_destroy(&a);
    dust_sim_destroy(&b);
}

/* Two materials (scenes of several materials: the pair table
 * pk[mat_i * n + mat_j]): every third particle of a harder, stickier,
 * denser ice whose delta_0 is ice's (E and gamma scaled alike), so the
 * initial equilibrium contacts stay valid.  Ice-ice, ice-other and
 * other-other pairs all have their own constants. */
TEST(two_materials)
{
    dust_system sys;
    CHECK(make_collision(&sys, 3.0, 19u, 30.0) == 0);
    sys.n_materials = 2;
    sys.materials[1] = sys.materials[0];
    sys.materials[1].youngs_modulus *= 1.3;
    sys.materials[1].surface_energy *= 1.3;
    sys.materials[1].density *= 1.5;
    for (size_t i = 0; i < sys.n; i++)
        sys.material[i] = (uint8_t)(i % 3 == 0);
    dust_effects e = pu_effects("viscous", 0.05);
    dust_counters c;
    compare_runs(&sys, &e, 2, exact ? 400 : 40, "two materials", &c);
    if (exact)
        CHECK(c.created > 0 && c.nlist_builds > 1);
    dust_system_free(&sys);
}

/* A longer collision with many rebuilds, compared at several points. */
TEST(collision_with_rebuilds)
{
    dust_system sys;
    CHECK(make_collision(&sys, 5.0, 3u, 20.0) == 0);
    dust_effects e = dust_effects_default();
    dust_counters c;
    compare_runs(&sys, &e, exact ? 4 : 2, exact ? 700 : 40, "collision", &c);
    fprintf(stderr, "  collision: %lld contacts, %lld created, %lld deleted, %lld builds\n", (long long)c.contacts,
            (long long)c.created, (long long)c.deleted, (long long)c.nlist_builds);
    if (exact)
        CHECK(c.deleted > 0 && c.nlist_builds > 3);
    dust_system_free(&sys);
}

/* CPU -> device -> CPU in one run equals the CPU all the way. */
TEST(engine_switching)
{
    dust_system sys;
    CHECK(make_collision(&sys, 3.0, 5u, 25.0) == 0);
    dust_effects e = dust_effects_default();
    dust_sim *a = NULL, *b = NULL;
    CHECK(sim_on(&a, &sys, &e, 0.05, DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
    CHECK(sim_on(&b, &sys, &e, 0.05, DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
    if (a && b) {
        char err[256] = "";
        CHECK(step(a, 300) == 0);
        CHECK(step(b, 100) == 0);
        CHECK(dust_sim_set_engine(b, engine, err, sizeof err) == DUST_OK);
        CHECK(dust_sim_engine(b) == engine);
        CHECK(step(b, 100) == 0);
        CHECK(dust_sim_set_engine(b, DUST_ENGINE_CPU, err, sizeof err) == DUST_OK);
        CHECK(dust_sim_engine(b) == DUST_ENGINE_CPU);
        CHECK(step(b, 100) == 0);
        CHECK(same_state(b, a, 1e-8, "switching"));
    }
    dust_sim_destroy(&a);
    dust_sim_destroy(&b);
    dust_system_free(&sys);
}

/* A state exported from the device engine continues on the CPU (and the
 * other way), as a checkpoint written by one engine resumes on the other. */
TEST(export_import_across_engines)
{
    dust_system sys;
    CHECK(make_collision(&sys, 3.0, 7u, 25.0) == 0);
    dust_effects e = pu_effects("viscous", 0.05);
    dust_sim *a = NULL, *b = NULL, *c = NULL;
    CHECK(sim_on(&a, &sys, &e, 0.05, DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
    CHECK(sim_on(&b, &sys, &e, 0.05, engine, DUST_CREATION_SUBSTEP) == DUST_OK);
    if (a && b) {
        CHECK(step(a, 400) == 0);
        CHECK(step(b, 200) == 0);
        dust_state st;
        CHECK(dust_sim_export(b, &st) == DUST_OK);
        char err[256] = "";
        CHECK(dust_sim_import(&c, &st, 1, err, sizeof err) == DUST_OK);
        dust_state_free(&st);
        if (c) {
            CHECK(dust_sim_set_engine(c, engine, err, sizeof err) == DUST_OK); /* and back to the device */
            CHECK(step(c, 100) == 0);
            CHECK(dust_sim_set_engine(c, DUST_ENGINE_CPU, err, sizeof err) == DUST_OK);
            CHECK(step(c, 100) == 0);
            CHECK(same_state(c, a, 1e-8, "export/import"));
        }
    }
    dust_sim_destroy(&a);
    dust_sim_destroy(&b);
    dust_sim_destroy(&c);
    dust_system_free(&sys);
}

/* Velocities changed on the host between steps reach the device. */
TEST(host_changes_reach_the_device)
{
    dust_system sys;
    CHECK(make_collision(&sys, 3.0, 9u, 10.0) == 0);
    dust_effects e = dust_effects_default();
    dust_sim *a = NULL, *b = NULL;
    CHECK(sim_on(&a, &sys, &e, 0.05, DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
    CHECK(sim_on(&b, &sys, &e, 0.05, engine, DUST_CREATION_SUBSTEP) == DUST_OK);
    if (a && b) {
        for (int r = 0; r < 3; r++) {
            CHECK(step(a, 50) == 0);
            CHECK(step(b, 50) == 0);
            double *va = dust_sim_velocities_mut(a), *vb = dust_sim_velocities_mut(b);
            double *wa = dust_sim_spins_mut(a), *wb = dust_sim_spins_mut(b);
            for (size_t i = 0; i < dust_sim_n(a); i += 7) {
                va[3 * i] = vb[3 * i] = -3.0 * (double)(r + 1);
                wa[3 * i + 2] = wb[3 * i + 2] = 1e7;
            }
        }
        CHECK(step(a, 50) == 0);
        CHECK(step(b, 50) == 0);
        CHECK(same_state(b, a, 1e-8, "host changes"));
    }
    dust_sim_destroy(&a);
    dust_sim_destroy(&b);
    dust_system_free(&sys);
}

/* A non-finite velocity stops both engines with the same error. */
TEST(errors_as_on_the_cpu)
{
    dust_system sys;
    CHECK(make_collision(&sys, 3.0, 13u, 10.0) == 0);
    dust_effects e = dust_effects_default();
    dust_sim *a = NULL, *b = NULL;
    CHECK(sim_on(&a, &sys, &e, 0.05, DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
    CHECK(sim_on(&b, &sys, &e, 0.05, engine, DUST_CREATION_SUBSTEP) == DUST_OK);
    if (a && b) {
        CHECK(step(a, 10) == 0);
        CHECK(step(b, 10) == 0);
        dust_sim_velocities_mut(a)[4] = NAN;
        dust_sim_velocities_mut(b)[4] = NAN;
        char ea[256] = "", eb[256] = "";
        dust_status sa = dust_sim_step(a, 5, ea, sizeof ea);
        dust_status sb = dust_sim_step(b, 5, eb, sizeof eb);
        CHECK(sa == DUST_ENONFINITE);
        CHECK(sb == DUST_ENONFINITE);
        CHECK(strstr(eb, "non-finite") != NULL);
        fprintf(stderr, "  cpu: %s\n  %s: %s\n", ea, dust_engine_name(engine), eb);
    }
    dust_sim_destroy(&a);
    dust_sim_destroy(&b);
    dust_system_free(&sys);
}

/* The same scene twice on the device engine: bitwise the same. */
TEST(run_to_run_determinism)
{
    int saved = exact;
    exact = 1;
    dust_system sys;
    CHECK(make_collision(&sys, 5.0, 17u, 20.0) == 0);
    dust_effects e = dust_effects_default();
    dust_sim *a = NULL, *b = NULL;
    CHECK(sim_on(&a, &sys, &e, 0.05, engine, DUST_CREATION_SUBSTEP) == DUST_OK);
    CHECK(sim_on(&b, &sys, &e, 0.05, engine, DUST_CREATION_SUBSTEP) == DUST_OK);
    if (a && b) {
        CHECK(step(a, 1500) == 0);
        CHECK(step(b, 1500) == 0);
        CHECK(same_state(b, a, 0.0, "determinism"));
    }
    dust_sim_destroy(&a);
    dust_sim_destroy(&b);
    dust_system_free(&sys);
    exact = saved;
}

/* Head-on pair at 8 m/s (docs/model.md §13.3): restitution as
 * on the CPU engine and within 0.01 of the analytic 0.6678. */
static double restitution(dust_engine eng, double v, double h)
{
    dust_material ice = dust_material_ice();
    double dt = h * dust_time_unit(&ice);
    dust_system sys;
    if (pu_pair_system(&sys, 2.0 * ice.radius + v * dt * 10.5, v, 0))
        return NAN;
    dust_effects e = dust_effects_default();
    dust_sim *s = NULL;
    dust_status st = sim_on(&s, &sys, &e, h, eng, DUST_CREATION_SUBSTEP);
    dust_system_free(&sys);
    if (st)
        return NAN;
    double result = NAN;
    for (int chunk = 0; chunk < 400; chunk++) {
        if (step(s, 50))
            break;
        dust_counters c;
        dust_sim_counters(s, &c);
        if (c.deleted > 0) {
            const double *vel = dust_sim_velocities(s);
            result = (vel[3] - vel[0]) / v;
            break;
        }
    }
    dust_sim_destroy(&s);
    return result;
}

TEST(pair_restitution)
{
    double ec = restitution(DUST_ENGINE_CPU, 8.0, 0.02), eg = restitution(engine, 8.0, 0.02);
    fprintf(stderr, "  e(8 m/s): cpu %.15f, %s %.15f\n", ec, dust_engine_name(engine), eg);
    CHECK_NEAR(eg, 0.6678, 0.01);
    if (exact)
        CHECK(eg == ec);
    else
        CHECK_NEAR(eg, ec, 1e-9);
}

/* Momentum to round-off and the energy balance at the CPU engine's level on
 * a random cluster without damping (docs/model.md, validation case 10):
 * |E_tot(t) - E_tot(0)| / E_kin(0) at the end of the run. */
TEST(cluster_conservation)
{
    dust_system sys;
    CHECK(pu_cluster(&sys, 6.0, 3u, 0.5, 5e6) == 0); /* the cluster of tests/physics/test_conservation.c */
    dust_effects e = dust_effects_default();
    double drift[2] = {0, 0};
    for (int k = 0; k < 2; k++) {
        dust_sim *s = NULL;
        CHECK(sim_on(&s, &sys, &e, 0.02, k ? engine : DUST_ENGINE_CPU, DUST_CREATION_SUBSTEP) == DUST_OK);
        if (!s)
            continue;
        pu_mom m0 = pu_momentum(s);
        dust_energy e0, e1;
        dust_sim_energy(s, &e0);
        CHECK(step(s, exact ? 2000 : 10000) == 0);
        pu_mom m1 = pu_momentum(s);
        dust_sim_energy(s, &e1);
        for (int c = 0; c < 3; c++) {
            CHECK_NEAR(m1.P[c], m0.P[c], 1e-12 * m0.p_scale);
            CHECK_NEAR(m1.L[c], m0.L[c], 1e-11 * m0.l_scale);
        }
        drift[k] = fabs(e1.total - e0.total) / (e0.kin_trans + e0.kin_rot);
        dust_sim_destroy(&s);
    }
    fprintf(stderr, "  energy drift / E_kin(0): cpu %.3g, %s %.3g\n", drift[0], dust_engine_name(engine), drift[1]);
    CHECK(drift[1] < 1e-3); /* the bound on the deviation of tests/physics/test_conservation.c */
    CHECK(drift[1] <= 2.0 * drift[0] + 1e-9);
    dust_system_free(&sys);
}

/* A small aggregate collision (R_agg/r1 = 8, 20 m/s) to the stopping rule:
 * the same outcome class, and N_lar within the chaos floor of
 * docs/accuracy.md (cuda; bitwise equal for gpu-host). */
TEST(aggregate_collision_outcome)
{
    dust_scene sc = dust_scene_default();
    sc.material = dust_material_ice();
    snprintf(sc.material_name, sizeof sc.material_name, "ice");
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = 20.0;
    sc.collision.seed = 3;
    sc.collision.aggregate.radius_over_r1 = 8.0;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.stop.when_decided = true;
    dust_result r[2];
    memset(r, 0, sizeof r);
    for (int k = 0; k < 2; k++) {
        sc.engine = k ? engine : DUST_ENGINE_CPU;
        dust_job *j = NULL;
        char err[256] = "";
        dust_status st = dust_job_new(&j, &sc, 1, err, sizeof err);
        if (st) {
            fprintf(stderr, "dust_job_new: %s\n", err);
            CHECK(0);
            return;
        }
        bool done = false;
        while (!done && st == DUST_OK)
            st = dust_job_advance(j, 5000, &done, err, sizeof err);
        CHECK(st == DUST_OK);
        CHECK(dust_job_result(j, &r[k], err, sizeof err) == DUST_OK);
        dust_job_destroy(&j);
    }
    fprintf(stderr, "  R/r1 = 8, 20 m/s: cpu N_lar %zu (%s, %lld steps), %s N_lar %zu (%s, %lld steps)\n",
            r[0].n_largest, dust_outcome_name(r[0].outcome), (long long)r[0].steps, dust_engine_name(engine),
            r[1].n_largest, dust_outcome_name(r[1].outcome), (long long)r[1].steps);
    CHECK(r[0].outcome == r[1].outcome);
    if (exact) {
        CHECK(r[0].n_largest == r[1].n_largest && r[0].steps == r[1].steps);
    } else {
        double dn = fabs((double)r[0].n_largest - (double)r[1].n_largest) / (double)r[0].n_total;
        CHECK(dn <= 0.05); /* |Δf_gro|-scale chaos floor at these sizes (docs/accuracy.md) */
    }
    dust_result_free(&r[0]);
    dust_result_free(&r[1]);
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        int e = dust_engine_parse(argv[1]);
        if (e < 0 || e == DUST_ENGINE_CPU) {
            fprintf(stderr, "usage: test_gpu_engine [gpu-host | cuda]\n");
            return 2;
        }
        engine = (dust_engine)e;
    }
    exact = engine == DUST_ENGINE_GPU_HOST;
    char why[256] = "";
    if (!dust_engine_available(engine, why, sizeof why)) {
        printf("SKIPPED: the %s engine cannot run here: %s\n", dust_engine_name(engine), why);
        return 77;
    }
    fprintf(stderr, "engine %s on %s\n", dust_engine_name(engine), dust_engine_device(engine));
    RUN(every_effect_combination);
    RUN(two_materials);
    RUN(collision_with_rebuilds);
    RUN(engine_switching);
    RUN(export_import_across_engines);
    RUN(host_changes_reach_the_device);
    RUN(errors_as_on_the_cpu);
    RUN(run_to_run_determinism);
    RUN(pair_restitution);
    RUN(cluster_conservation);
    RUN(aggregate_collision_outcome);
    return test_summary();
}
