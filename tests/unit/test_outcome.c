/*
 * test_outcome.c -- the pieces of the stopping rule (core/job/outcome.c, the
 * events of core/job/job.c; dust.h dust_stop) on hand-made systems and tiny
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
 *     contacts still yield after the default decision;
 *   - the earliest decidable step that dust_job_progress reports is the
 *     first check step (a multiple of the check interval K, or max_steps)
 *     at or after stop.min_time, exactly: the stuck pair, which is decided
 *     at the first check past t_min, stops at that very step; min_time 0
 *     gives K, a min_time just below t_max gives max_steps (and the pair is
 *     decided there), one beyond t_max gives none (-1, never decided); an
 *     imported job reports the same step.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "job/outcome.h"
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

/* A new job of sc and its progress before the first step. */
static dust_job *job_at_start(dust_scene sc, dust_progress *p)
{
    char err[512];
    dust_job *j = NULL;
    CHECK(dust_job_new(&j, &sc, 1, err, sizeof err) == DUST_OK);
    if (j)
        dust_job_progress(j, p);
    else
        memset(p, 0, sizeof *p);
    return j;
}

static void run_out(dust_job *j, dust_progress *p)
{
    char err[512];
    bool fin = false;
    while (!fin)
        CHECK(dust_job_advance(j, -1, &fin, err, sizeof err) == DUST_OK);
    dust_job_progress(j, p);
}

TEST(decidable_step_is_the_first_check_past_min_time)
{
    dust_scene sc = dust_scene_default();
    sc.pair.relative_velocity = 5.0; /* stuck, decided at the first check past t_min */
    sc.stop.when_decided = true;
    dust_progress p0, p1;
    dust_job *j = job_at_start(sc, &p0);
    if (!j)
        return;
    dust_job_state st;
    CHECK(dust_job_export(j, &st) == DUST_OK);
    const int64_t k = st.check_every;
    const double dt = dust_sim_dt(dust_job_sim(j)), t_min = dust_job_scene(j)->stop.min_time;
    dust_job_state_free(&st);
    printf("stuck pair: K = %lld, max_steps %lld, t_min %.6g s, decidable from step %lld (t %.6g s)\n",
           (long long)k, (long long)p0.max_steps, t_min, (long long)p0.decidable_step, p0.decidable_time);
    CHECK(p0.when_decided && !p0.decided && p0.step == 0);
    CHECK(p0.decidable_step > k && p0.decidable_step < p0.max_steps && p0.decidable_step % k == 0);
    CHECK((double)p0.decidable_step * dt >= t_min && (double)(p0.decidable_step - k) * dt < t_min);
    CHECK(p0.decidable_time == (double)p0.decidable_step * dt);

    /* half-way there, through a checkpoint: the same step */
    char err[512];
    bool fin = false;
    CHECK(dust_job_advance(j, p0.decidable_step / 2, &fin, err, sizeof err) == DUST_OK && !fin);
    CHECK(dust_job_export(j, &st) == DUST_OK);
    dust_job *k2 = NULL;
    CHECK(dust_job_import(&k2, &st, 1, err, sizeof err) == DUST_OK);
    dust_job_state_free(&st);
    if (k2) {
        dust_job_progress(k2, &p1);
        CHECK(p1.decidable_step == p0.decidable_step && p1.decidable_time == p0.decidable_time && !p1.decided);
        dust_job_destroy(&k2);
    }
    run_out(j, &p1);
    CHECK(p1.finished && p1.decided && p1.step == p0.decidable_step);
    CHECK(p1.decidable_step == p0.decidable_step);
    dust_job_destroy(&j);

    /* min_time 0: the first check */
    dust_scene s0 = sc;
    s0.stop.min_time = 0.0;
    j = job_at_start(s0, &p1);
    CHECK(p1.decidable_step == k);
    dust_job_destroy(&j);

    /* min_time half a step before the last step: only the last step qualifies */
    dust_scene s1 = sc;
    s1.stop.min_time = ((double)p0.max_steps - 0.5) * dt;
    j = job_at_start(s1, &p1);
    CHECK(p1.decidable_step == p0.max_steps && p1.max_steps == p0.max_steps);
    if (j) {
        run_out(j, &p1);
        CHECK(p1.decided && p1.step == p0.max_steps);
        dust_job_destroy(&j);
    }

    /* min_time beyond max_time: never decidable, never decided */
    dust_scene s2 = sc;
    s2.stop.min_time = 2.0 * dust_scene_crossing_time(&sc) + (double)p0.max_steps * dt;
    j = job_at_start(s2, &p1);
    CHECK(p1.decidable_step == -1 && isnan(p1.decidable_time));
    if (j) {
        run_out(j, &p1);
        CHECK(!p1.decided && p1.step == p0.max_steps && p1.decidable_step == -1);
        dust_job_destroy(&j);
    }

    /* when_decided false: reported all the same */
    dust_scene s3 = sc;
    s3.stop.when_decided = false;
    j = job_at_start(s3, &p1);
    CHECK(!p1.when_decided && p1.decidable_step == p0.decidable_step);
    dust_job_destroy(&j);
}

int main(void)
{
    RUN(origin_separation);
    RUN(every_fragment_must_recede);
    RUN(stretch_event_holds_the_decision);
    RUN(dissipation_event_holds_the_decision);
    RUN(decidable_step_is_the_first_check_past_min_time);
    return test_summary();
}
