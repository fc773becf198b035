/*
 * test_stopping_bed.c -- the stopping rule on collisions that bounce or
 * stick (issue 12; the full set is bench/stopping.sh, docs/stopping.md).
 *
 * Dense CPE aggregates bounce, less dense ones stick.  Each case runs once
 * to max_time = t_touch + 10 T_R with when_decided false; the job records
 * its first decided check, which is bit for bit what a run stopping there
 * gives (test_early_stop proves it, state hash included).  For every case:
 * the rule must decide before max_time, and N_lar and the outcome class at
 * the decision must equal those at max_time.  The cases must include a
 * bounce and a stick, so that both sides of the boundary are covered.
 *
 * Cases: R_agg/r1 = 8 at 10 m/s, filling factor 0.65 (bounces) and 0.55
 * (sticks), seed 1.  Built with -DSTOPPING_BED_LONG (label "long"): the
 * R_agg/r1 = 12 cases of docs/stopping.md at 5 and 10 m/s, filling
 * factors 0.5-0.65.  The runs are independent jobs spread over two
 * threads.
 */
#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

typedef struct bed_case {
    double radius, phi, v;
    unsigned seed;
} bed_case;

static const bed_case cases[] = {
#ifndef STOPPING_BED_LONG
    {8, 0.65, 10, 1},
    {8, 0.55, 10, 1},
#else
    {12, 0.50, 5, 1}, {12, 0.55, 5, 1}, {12, 0.60, 5, 1}, {12, 0.65, 5, 1}, {12, 0.65, 10, 2},
#endif
};
#define N_CASES (sizeof cases / sizeof cases[0])

typedef struct bed_run {
    dust_status st;
    char err[256];
    dust_result r;
    double t_r;
} bed_run;

static void run_case(const bed_case *c, bed_run *out)
{
    memset(out, 0, sizeof *out);
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.aggregate.radius_over_r1 = c->radius;
    sc.collision.aggregate.filling_factor = c->phi;
    sc.collision.relative_velocity = c->v;
    sc.collision.seed = c->seed;
    sc.stop.when_decided = false;
    dust_job *j = NULL;
    out->st = dust_job_new(&j, &sc, 1, out->err, sizeof out->err);
    if (out->st != DUST_OK)
        return;
    bool fin = false;
    while (!fin && out->st == DUST_OK)
        out->st = dust_job_advance(j, 50000, &fin, out->err, sizeof out->err);
    if (out->st == DUST_OK)
        out->st = dust_job_result(j, &out->r, out->err, sizeof out->err);
    out->t_r = dust_scene_crossing_time(dust_job_scene(j));
    dust_job_destroy(&j);
}

TEST(decided_outcome_is_the_full_length_outcome)
{
    static bed_run runs[N_CASES];
#pragma omp parallel for schedule(dynamic, 1) num_threads(2)
    for (int k = 0; k < (int)N_CASES; k++)
        run_case(&cases[k], &runs[k]);
    int sticks = 0, bounces = 0;
    for (size_t k = 0; k < N_CASES; k++) {
        const bed_case *c = &cases[k];
        bed_run *b = &runs[k];
        CHECK(b->st == DUST_OK);
        if (b->st != DUST_OK) {
            fprintf(stderr, "  case %zu: %s\n", k, b->err);
            continue;
        }
        const dust_result *r = &b->r;
        const dust_decision *d = &r->decision;
        printf("R_agg/r1 %g phi %.2f v %g seed %u (N %zu): at t_max %s, N_lar %zu; decided at %.2f T_R: %s, "
               "N_lar %zu\n",
               c->radius, c->phi, c->v, c->seed, r->n_total, dust_outcome_name(r->outcome), r->n_largest,
               d->reached ? d->time / b->t_r : -1.0, d->reached ? dust_outcome_name(d->outcome) : "-",
               d->n_largest);
        CHECK(r->stopped_because == DUST_STOP_MAX_TIME);
        CHECK(d->reached && d->step < r->steps);
        CHECK(d->n_largest == r->n_largest);
        CHECK(d->outcome == r->outcome);
        sticks += r->outcome == DUST_OUTCOME_STICKING;
        bounces += r->outcome == DUST_OUTCOME_BOUNCING;
        dust_result_free(&b->r);
    }
    CHECK(sticks > 0 && bounces > 0);
}

int main(void)
{
    RUN(decided_outcome_is_the_full_length_outcome);
    return test_summary();
}
