/*
 * test_early_stop.c -- the required test of docs/model.md §16: on small cases
 * the early-stopped run ("decided") gives the same N_lar as the same scene
 * run to max_time.
 *
 * Cases: head-on collisions of R_agg/r1 = 8 aggregates (N = 205 each) at
 * 10 and 20 m/s, seeds 1 and 2, without damping and with {"viscous", zeta =
 * 0.1}; a grazing collision (b_imp = 1.95 R_agg, 20 m/s) that ends as two
 * receding fragments, both damping settings; and two-particle scenes that
 * stick or bounce (undamped 5 and 8 m/s; viscous 0.1 at 10 and 15 m/s,
 * threshold 12.24 m/s, §9).  Built with -DEARLY_STOP_LONG (label "long")
 * it runs R_agg/r1 = 10 at 5 m/s and R_agg/r1 = 8 at 2 m/s instead.
 * For every case both runs use the default stopping parameters (§16); the
 * early run must stop "decided" before max_time in most cases (undamped
 * remnants may keep ringing), and N_lar and the outcome class must agree.
 *
 * The full-length run records its first decided check (dust_result
 * decision) without stopping.  The rule only reads the state, so that
 * record must be the early run's result bit for bit: the same step, time,
 * N_lar, fragment count, f_gro and class in every case.  For the first
 * decided collision a third job runs with when_decided false to exactly
 * the decision step, and its exported state must hash (dust_state_hash)
 * to the early run's final state: one run to max_time gives both answers.
 * The runs are independent jobs and are spread over two threads.
 *
 * stop.events = "outcome" (only a change of the contacts between target
 * and projectile grains, or of the fragments, is a contact event): every
 * collision case again to max_time with it.  The trajectory does not
 * depend on the rule (the final state hashes equal the "all" runs'); its
 * decision must give the full-length N_lar and class; and a run exported
 * half-way to its decision and imported again (the signature of the events
 * is the job state's seen_events) decides at the same step, bit for bit.
 */
#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

typedef struct es_case {
    dust_setup_kind kind;
    double radius;   /* R_agg / r1 (collisions) */
    double v;        /* m/s */
    double b_over_R; /* impact parameter / R_agg */
    uint64_t seed;
    double zeta;     /* viscous damping ratio, 0 = none */
} es_case;

typedef struct es_run {
    dust_status st;
    char err[256];
    size_t n_largest, n_fragments, n_total;
    dust_outcome outcome;
    dust_stop_reason reason;
    double time, max_time, t_r;
    int64_t steps;
    dust_decision decision;
    uint64_t hash; /* of the final state */
} es_run;

static const es_case cases[] = {
#ifndef EARLY_STOP_LONG
    {DUST_SETUP_COLLISION, 8, 10, 0, 1, 0},      {DUST_SETUP_COLLISION, 8, 10, 0, 2, 0},
    {DUST_SETUP_COLLISION, 8, 10, 0, 1, 0.1},    {DUST_SETUP_COLLISION, 8, 10, 0, 2, 0.1},
    {DUST_SETUP_COLLISION, 8, 20, 0, 1, 0},      {DUST_SETUP_COLLISION, 8, 20, 0, 2, 0},
    {DUST_SETUP_COLLISION, 8, 20, 0, 1, 0.1},    {DUST_SETUP_COLLISION, 8, 20, 0, 2, 0.1},
    {DUST_SETUP_COLLISION, 8, 20, 1.95, 1, 0},   {DUST_SETUP_COLLISION, 8, 20, 1.95, 1, 0.1},
    {DUST_SETUP_PAIR, 0, 5, 0, 0, 0},            {DUST_SETUP_PAIR, 0, 8, 0, 0, 0},
    {DUST_SETUP_PAIR, 0, 10, 0, 0, 0.1},         {DUST_SETUP_PAIR, 0, 15, 0, 0, 0.1},
#else
    {DUST_SETUP_COLLISION, 10, 5, 0, 1, 0},      {DUST_SETUP_COLLISION, 10, 5, 0, 2, 0},
    {DUST_SETUP_COLLISION, 10, 5, 0, 1, 0.1},    {DUST_SETUP_COLLISION, 10, 5, 0, 2, 0.1},
    {DUST_SETUP_COLLISION, 8, 2, 0, 1, 0},       {DUST_SETUP_COLLISION, 8, 2, 0, 1, 0.1},
    {DUST_SETUP_COLLISION, 10, 10, 1.9, 2, 0},   {DUST_SETUP_COLLISION, 10, 10, 1.9, 2, 0.1},
#endif
};
#define N_CASES (sizeof cases / sizeof cases[0])

static dust_scene case_scene(const es_case *c)
{
    dust_scene sc = dust_scene_default();
    sc.kind = c->kind;
    if (c->kind == DUST_SETUP_COLLISION) {
        sc.collision.relative_velocity = c->v;
        sc.collision.seed = c->seed;
        sc.collision.aggregate.radius_over_r1 = c->radius;
        sc.collision.impact_parameter = c->b_over_R * c->radius * sc.material.radius;
    } else {
        sc.pair.relative_velocity = c->v;
    }
    if (c->zeta > 0.0) {
        snprintf(sc.effects.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "%s", "viscous");
        sc.effects.damping_ratio = c->zeta;
    }
    return sc;
}

/* Runs a case (to the end, or to exactly `until` steps when > 0) with the
 * given contact events; with split > 0 the job is exported at that step,
 * destroyed and imported again (a checkpoint in memory). */
static void run_events(const es_case *c, bool when_decided, int64_t until, dust_stop_events events, int64_t split,
                       es_run *out)
{
    memset(out, 0, sizeof *out);
    dust_scene sc = case_scene(c);
    sc.stop.when_decided = when_decided;
    sc.stop.events = events;
    dust_job *job = NULL;
    out->st = dust_job_new(&job, &sc, 1, out->err, sizeof out->err);
    if (out->st != DUST_OK)
        return;
    bool fin = false;
    if (split > 0) {
        out->st = dust_job_advance(job, split, &fin, out->err, sizeof out->err);
        dust_job_state js;
        if (out->st == DUST_OK)
            out->st = dust_job_export(job, &js);
        dust_job_destroy(&job);
        if (out->st == DUST_OK) {
            out->st = dust_job_import(&job, &js, 1, out->err, sizeof out->err);
            dust_job_state_free(&js);
        }
        if (out->st != DUST_OK)
            return;
    }
    while (!fin && out->st == DUST_OK) {
        int64_t left = until > 0 ? until - dust_sim_steps(dust_job_sim(job)) : 50000;
        if (left <= 0)
            break;
        out->st = dust_job_advance(job, left < 50000 ? left : 50000, &fin, out->err, sizeof out->err);
    }
    if (out->st == DUST_OK) {
        dust_job_state js;
        out->st = dust_job_export(job, &js);
        if (out->st == DUST_OK)
            out->hash = dust_state_hash(&js.sim);
        dust_job_state_free(&js);
    }
    if (out->st == DUST_OK) {
        dust_result r;
        out->st = dust_job_result(job, &r, out->err, sizeof out->err);
        if (out->st == DUST_OK) {
            out->n_largest = r.n_largest;
            out->n_fragments = r.n_fragments;
            out->n_total = r.n_total;
            out->outcome = r.outcome;
            out->reason = r.stopped_because;
            out->time = r.time;
            out->steps = r.steps;
            out->decision = r.decision;
            dust_result_free(&r);
        }
        out->max_time = dust_job_scene(job)->stop.max_time;
        out->t_r = dust_scene_crossing_time(dust_job_scene(job));
    }
    dust_job_destroy(&job);
}

static void run_one(const es_case *c, bool when_decided, int64_t until, es_run *out)
{
    run_events(c, when_decided, until, DUST_EVENTS_ALL, 0, out);
}

static es_run runs[2 * N_CASES]; /* [2c]: early, [2c + 1]: to max_time; events "all" */

TEST(early_stop_matches_max_time)
{
    const int n_runs = (int)(2 * N_CASES);
    /* longest first: the max_time runs (odd k) of the slow cases */
#pragma omp parallel for schedule(dynamic, 1) num_threads(2)
    for (int k = 0; k < n_runs; k++) {
        int idx = n_runs - 1 - k;
        run_one(&cases[idx / 2], idx % 2 == 0, 0, &runs[idx]);
    }
    int decided = 0, replayed = 0;
    for (size_t c = 0; c < N_CASES; c++) {
        const es_case *cs = &cases[c];
        const es_run *e = &runs[2 * c], *f = &runs[2 * c + 1];
        CHECK(e->st == DUST_OK && f->st == DUST_OK);
        if (e->st != DUST_OK || f->st != DUST_OK) {
            fprintf(stderr, "  case %zu failed: %s %s\n", c, e->err, f->err);
            continue;
        }
        printf("%-9s R/r1 %4.0f v %4.1f b/R %.2f seed %llu zeta %.2f: early N_lar %5zu (%zu fragments, %s at "
               "%.2f T_R) | full N_lar %5zu (%zu fragments, %s at %.2f T_R) %s\n",
               cs->kind == DUST_SETUP_PAIR ? "pair" : "collision", cs->radius, cs->v, cs->b_over_R,
               (unsigned long long)cs->seed, cs->zeta, e->n_largest, e->n_fragments, dust_stop_reason_name(e->reason),
               e->time / e->t_r, f->n_largest, f->n_fragments, dust_stop_reason_name(f->reason), f->time / f->t_r,
               dust_outcome_name(e->outcome));
        CHECK(e->n_largest == f->n_largest);
        CHECK(e->outcome == f->outcome);
        CHECK(f->reason == DUST_STOP_MAX_TIME);
        CHECK(e->reason != DUST_STOP_NONE);
        if (e->reason == DUST_STOP_DECIDED) {
            decided++;
            CHECK(e->time < f->time);
        }
        /* the full run's record of its first decision is the early run's result, bit for bit */
        const dust_decision *d = &f->decision;
        CHECK(d->reached == (e->reason == DUST_STOP_DECIDED));
        CHECK(e->decision.reached == d->reached);
        if (d->reached) {
            CHECK(d->step == e->steps && d->n_largest == e->n_largest && d->n_fragments == e->n_fragments &&
                  d->outcome == e->outcome);
            CHECK(memcmp(&d->time, &e->time, sizeof d->time) == 0);
            CHECK(memcmp(&d->f_gro, &e->decision.f_gro, sizeof d->f_gro) == 0);
            CHECK(e->decision.step == e->steps);
            if (!replayed && cs->kind == DUST_SETUP_COLLISION) {
                es_run rep;
                run_one(cs, false, d->step, &rep);
                CHECK(rep.st == DUST_OK && rep.steps == d->step);
                CHECK(rep.hash == e->hash);
                printf("  replay without stopping to step %lld: state hash %016llx, early run's %016llx\n",
                       (long long)rep.steps, (unsigned long long)rep.hash, (unsigned long long)e->hash);
                replayed = 1;
            }
        }
    }
    CHECK(replayed);
    printf("%d of %zu early runs stopped as decided\n", decided, N_CASES);
    CHECK(2 * decided >= (int)N_CASES);
}

TEST(outcome_events_decide_the_full_length_answer)
{
    static es_run out[N_CASES];
    int n = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(2)
    for (int k = 0; k < (int)N_CASES; k++)
        if (cases[k].kind == DUST_SETUP_COLLISION)
            run_events(&cases[k], false, 0, DUST_EVENTS_OUTCOME, 0, &out[k]);
    int decided = 0, earlier = 0, resumed = 0;
    for (size_t c = 0; c < N_CASES; c++) {
        if (cases[c].kind != DUST_SETUP_COLLISION)
            continue;
        n++;
        const es_run *o = &out[c], *f = &runs[2 * c + 1];
        CHECK(o->st == DUST_OK && f->st == DUST_OK);
        if (o->st != DUST_OK || f->st != DUST_OK) {
            fprintf(stderr, "  case %zu failed: %s\n", c, o->err);
            continue;
        }
        CHECK(o->hash == f->hash); /* the rule only reads the state */
        CHECK(o->n_largest == f->n_largest && o->outcome == f->outcome);
        const dust_decision *d = &o->decision;
        printf("collision %zu: outcome events decide %s at %.2f T_R (N_lar %zu), all events %s at %.2f T_R; "
               "full length %s, N_lar %zu\n",
               c, d->reached ? dust_outcome_name(d->outcome) : "never", d->reached ? d->time / o->t_r : 0.0,
               d->n_largest, f->decision.reached ? dust_outcome_name(f->decision.outcome) : "never",
               f->decision.reached ? f->decision.time / f->t_r : 0.0, dust_outcome_name(o->outcome), o->n_largest);
        if (!d->reached)
            continue;
        decided++;
        CHECK(d->n_largest == o->n_largest && d->outcome == o->outcome);
        if (f->decision.reached && d->step < f->decision.step)
            earlier++;
        if (!resumed) {
            es_run r;
            run_events(&cases[c], true, 0, DUST_EVENTS_OUTCOME, d->step / 2, &r);
            CHECK(r.st == DUST_OK && r.reason == DUST_STOP_DECIDED && r.steps == d->step);
            CHECK(memcmp(&r.decision.time, &d->time, sizeof d->time) == 0 && r.n_largest == d->n_largest);
            printf("  exported at step %lld and imported: decided at step %lld (to max_time: %lld)\n",
                   (long long)(d->step / 2), (long long)r.steps, (long long)d->step);
            resumed = 1;
        }
    }
    CHECK(resumed);
    printf("%d of %d collisions decided with outcome events, %d of them earlier than with all events\n", decided, n,
           earlier);
    CHECK(2 * decided >= n);
}

int main(void)
{
    RUN(early_stop_matches_max_time);
    RUN(outcome_events_decide_the_full_length_answer);
    return test_summary();
}
