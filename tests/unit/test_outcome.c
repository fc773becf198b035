/*
 * test_outcome.c -- the pieces of the stopping rule (core/outcome.c, the
 * events of core/job.c; dust.h dust_stop) on hand-made systems and tiny
 * jobs.
 *
 * Proves:
 *   - the origin separation of the largest fragment is the distance between
 *     the mass-weighted centres of its target-origin and projectile-origin
 *     particles (to round-off), and NaN when it holds one origin;
 *   - (c) asks every fragment, not only the second largest, to recede from
 *     the largest: a third fragment moving towards it keeps the outcome
 *     open, and so does one that recedes but is still within
 *     separation_gap of it; the same system with that fragment receding and
 *     far is decided;
 *   - a stretch event holds a decision back: a stuck pair (undamped, 5 m/s,
 *     its separation ringing by less than 0.02 r1) is decided at t_min with
 *     the default tolerance of 0.05 r1 and never with tolerance 0 (its
 *     separation rises every period); the job's state records the events;
 *   - a dissipation event holds a decision back: a small aggregate
 *     collision (R_agg/r1 = 5, 10 m/s) decided under the default rate is
 *     decided at least 0.5 T_R later (or never) with rate 0, since its
 *     contacts still yield after the default decision.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "job_internal.h"
#include "testlib.h"

/* Five ice spheres: 0-1 bonded (C1, target 0, projectile 1 by index with
 * n_target = 1), 2 alone on +x, 3 alone on -x at x3 with velocity v3 (x),
 * 4 alone far on +y. */
static dust_sim *five(double x3, double v3)
{
    dust_material ice = dust_material_ice();
    const double r = ice.radius, d = 2.0 * r;
    dust_system sys;
    if (dust_system_alloc(&sys, 5, 1) != DUST_OK)
        return NULL;
    sys.n_materials = 1;
    sys.materials[0] = ice;
    double x[5][3] = {{-0.5 * d, 0, 0}, {0.5 * d, 0, 0}, {20 * r, 0, 0}, {x3, 0, 0}, {0, 30 * r, 0}};
    double v[5][3] = {{0, 0, 0}, {0, 0, 0}, {1.0, 0, 0}, {v3, 0, 0}, {0, 1.0, 0}};
    for (int i = 0; i < 5; i++)
        for (int c = 0; c < 3; c++) {
            sys.x[3 * i + c] = x[i][c];
            sys.v[3 * i + c] = v[i][c];
            sys.w[3 * i + c] = 0.0;
        }
    sys.contacts[0] = 0;
    sys.contacts[1] = 1;
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = dust_effects_default();
    p.time_step = 0.05;
    char err[256];
    dust_sim *s = NULL;
    if (dust_sim_new(&s, &sys, &p, err, sizeof err) != DUST_OK)
        fprintf(stderr, "dust_sim_new: %s\n", err);
    dust_system_free(&sys);
    return s;
}

static bool decided_now(dust_sim *s)
{
    dust_fragments f;
    if (dust_sim_fragments(s, &f) != DUST_OK)
        return false;
    dust_stop stop;
    memset(&stop, 0, sizeof stop);
    stop.min_time = 0.0;
    stop.quiet_window = 0.0;
    stop.separation_gap = 0.5 * dust_sim_radius(s, 0);
    bool dec = false;
    CHECK(dust_outcome_decided(s, &f, &stop, -INFINITY, &dec) == DUST_OK);
    dust_fragments_free(&f);
    return dec;
}

TEST(origin_separation)
{
    dust_material ice = dust_material_ice();
    dust_sim *s = five(-20 * ice.radius, -1.0);
    CHECK(s != NULL);
    if (!s)
        return;
    dust_fragments f;
    CHECK(dust_sim_fragments(s, &f) == DUST_OK);
    CHECK(f.n_fragments == 4 && f.sizes[0] == 2 && f.label[0] == 0 && f.label[1] == 0);
    const double *x = dust_sim_positions(s);
    double d = dust_fragment_origin_separation(s, &f, 1);
    CHECK_CLOSE(d, fabs(x[3] - x[0]), 1e-15);
    CHECK(isnan(dust_fragment_origin_separation(s, &f, 2))); /* C1 all target */
    CHECK(isnan(dust_fragment_origin_separation(s, &f, 0))); /* C1 all projectile */
    dust_fragments_free(&f);
    dust_sim_destroy(&s);
}

TEST(every_fragment_must_recede)
{
    dust_material ice = dust_material_ice();
    const double r = ice.radius;
    struct {
        double x3, v3;
        bool expect;
        const char *what;
    } c[] = {
        {-20 * r, -1.0, true, "third fragment receding, far"},
        {-20 * r, +1.0, false, "third fragment approaching the largest"},
        {-1.0 * r - 2.2 * r, -1.0, false, "third fragment receding, 0.2 r1 from the largest"},
    };
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        dust_sim *s = five(c[k].x3, c[k].v3);
        CHECK(s != NULL);
        if (!s)
            continue;
        bool dec = decided_now(s);
        printf("%s: %s\n", c[k].what, dec ? "decided" : "open");
        CHECK(dec == c[k].expect);
        dust_sim_destroy(&s);
    }
}

static dust_result run_job(dust_scene sc, dust_job_state *end)
{
    dust_result r;
    memset(&r, 0, sizeof r);
    char err[512];
    dust_job *j = NULL;
    CHECK(dust_job_new(&j, &sc, 1, err, sizeof err) == DUST_OK);
    if (!j)
        return r;
    bool fin = false;
    while (!fin)
        CHECK(dust_job_advance(j, -1, &fin, err, sizeof err) == DUST_OK);
    CHECK(dust_job_result(j, &r, err, sizeof err) == DUST_OK);
    if (end)
        CHECK(dust_job_export(j, end) == DUST_OK);
    dust_job_destroy(&j);
    return r;
}

TEST(stretch_event_holds_the_decision)
{
    dust_scene sc = dust_scene_default();
    sc.pair.relative_velocity = 5.0; /* below the 5.95 m/s threshold: stuck, ringing */
    sc.stop.when_decided = false;
    dust_job_state st;
    dust_result a = run_job(sc, &st);
    double t_r = dust_scene_crossing_time(&sc), t_min = st.scene.stop.min_time;
    printf("stuck pair, tolerance 0.05 r1: decided at %.3f T_R (t_min %.3f T_R), last stretch event %g\n",
           a.decision.time / t_r, t_min / t_r, st.t_last_stretch);
    CHECK(a.decision.reached && a.decision.n_largest == 2);
    CHECK(a.decision.time - t_min < 0.011 * t_r); /* the first check at or after t_min */
    CHECK(st.t_last_stretch == -INFINITY && !isnan(st.stretch_low));
    dust_job_state_free(&st);
    dust_result_free(&a);

    sc.stop.stretch_tolerance = 0.0;
    dust_result b = run_job(sc, &st);
    printf("stuck pair, tolerance 0: %s, last stretch event at %.3f T_R of %.3f\n",
           b.decision.reached ? "decided" : "never decided", st.t_last_stretch / t_r, b.time / t_r);
    CHECK(!b.decision.reached && b.n_largest == 2);
    CHECK(b.time - st.t_last_stretch < 0.5 * t_r);
    dust_job_state_free(&st);
    dust_result_free(&b);
}

TEST(dissipation_event_holds_the_decision)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = 10.0;
    sc.collision.aggregate.radius_over_r1 = 5; /* 50 particles each */
    sc.stop.when_decided = false;
    dust_job_state st;
    dust_result a = run_job(sc, &st);
    double t_r = dust_scene_crossing_time(&sc);
    printf("R_agg/r1 = 5 at 10 m/s, rate 0.05: %s at %.3f T_R (%s, N_lar %zu)\n",
           a.decision.reached ? "decided" : "never decided", a.decision.time / t_r, dust_outcome_name(a.outcome),
           a.n_largest);
    CHECK(a.decision.reached);
    dust_job_state_free(&st);
    dust_result_free(&a);

    sc.stop.dissipation_rate = 0.0;
    dust_result b = run_job(sc, &st);
    printf("R_agg/r1 = 5 at 10 m/s, rate 0: %s at %.3f T_R, last dissipation event at %.3f T_R of %.3f\n",
           b.decision.reached ? "decided" : "never decided", b.decision.time / t_r, st.t_last_dissipation / t_r,
           b.time / t_r);
    /* held back: later than with the default rate (or never), and the network still yields after it */
    CHECK(!b.decision.reached || b.decision.time > a.decision.time + 0.5 * t_r);
    CHECK(st.t_last_dissipation > a.decision.time);
    CHECK(b.n_largest == a.n_largest);
    dust_job_state_free(&st);
    dust_result_free(&b);
}

int main(void)
{
    RUN(origin_separation);
    RUN(every_fragment_must_recede);
    RUN(stretch_event_holds_the_decision);
    RUN(dissipation_event_holds_the_decision);
    return test_summary();
}
