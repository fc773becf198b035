/*
 * test_plan.c -- the slot rule of search/search.h (dust_search_plan) and
 * the chooser's determinism: the same outcomes choose the same points,
 * whatever the order in which pending runs finish; a search resumed from
 * its finished slots alone chooses what it chose before; the edge cases
 * (budget, precision, void slots, batch = budget, malformed slot lists),
 * and the min_runs guard of the precision rule.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "search.h"
#include "testlib.h"

static dust_search_spec spec(unsigned budget, unsigned batch, double precision)
{
    dust_search_spec sp;
    dust_search_spec_init(&sp);
    sp.lo = 0.4;
    sp.hi = 0.7;
    sp.budget = budget;
    sp.batch = batch;
    sp.precision = precision;
    sp.n_xc = 121;
    sp.n_sigma = 12;
    sp.min_runs = 0; /* the slot rule alone; min_runs has its own test */
    return sp;
}

static uint64_t mix(uint64_t z)
{
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

/* The outcome of a slot: a function of its index and x only (a probit at
 * 0.56, sigma 0.02), so any finish order gives the same outcomes. */
static dust_search_state outcome(unsigned k, double x, int voids)
{
    if (voids && k % 5 == 3)
        return DUST_SEARCH_VOID;
    double u = (double)(mix(1000 + k) >> 11) * 0x1.0p-53;
    double p = 0.5 * erfc(-((0.56 - x) / 0.02) / sqrt(2.0));
    return u < p ? DUST_SEARCH_SUCCESS : DUST_SEARCH_FAILURE;
}

/* Runs a whole search; order 0: oldest pending finishes first, 1: newest,
 * 2..: a seeded random pending one.  Returns the slots chosen, x in xs. */
static unsigned run_search(const dust_search_spec *sp, int order, int voids, double *xs, dust_search_plan_out *last)
{
    dust_search_slot *sl = calloc(sp->budget, sizeof *sl);
    uint64_t rs = (uint64_t)order * 7919;
    char msg[256];
    dust_search_plan_out o;
    memset(&o, 0, sizeof o);
    for (int guard = 0; guard < 10000; guard++) {
        if (dust_search_plan(sp, sl, sp->budget, &o, msg, sizeof msg) != DUST_SEARCH_OK) {
            fprintf(stderr, "plan: %s\n", msg);
            CHECK(0);
            break;
        }
        for (unsigned i = 0; i < o.n_new; i++) {
            sl[o.first_new + i].x = o.x[i];
            sl[o.first_new + i].state = DUST_SEARCH_PENDING;
        }
        if (o.done)
            break;
        unsigned pend[DUST_SEARCH_MAX_BATCH], np = 0;
        for (unsigned k = 0; k < sp->budget; k++)
            if (sl[k].state == DUST_SEARCH_PENDING)
                pend[np++] = k;
        CHECK(np > 0);
        if (np == 0)
            break;
        CHECK(np <= sp->batch);
        unsigned pick = order == 0 ? pend[0] : order == 1 ? pend[np - 1] : pend[mix(rs++) % np];
        sl[pick].state = outcome(pick, sl[pick].x, voids);
    }
    for (unsigned k = 0; k < o.n_chosen; k++)
        xs[k] = sl[k].x;
    if (last)
        *last = o;
    free(sl);
    return o.n_chosen;
}

TEST(finish_order_does_not_matter)
{
    /* batch 9: more than 6 pending, the seeded fantasies */
    const unsigned batches[] = {1, 2, 3, 4, 9};
    for (unsigned bi = 0; bi < 5; bi++) {
        unsigned batch = batches[bi];
        dust_search_spec sp = spec(30, batch, 0.012);
        double ref[30], xs[30];
        dust_search_plan_out o0, o;
        unsigned n0 = run_search(&sp, 0, 0, ref, &o0);
        CHECK(n0 >= batch + 1);
        for (int order = 1; order < 6; order++) {
            unsigned n = run_search(&sp, order, 0, xs, &o);
            CHECK(n == n0);
            CHECK(o.phase == o0.phase && o.stop_m == o0.stop_m);
            for (unsigned k = 0; k < n && k < n0; k++)
                CHECK(xs[k] == ref[k]); /* bitwise */
        }
        /* the same again: the same points */
        unsigned n = run_search(&sp, 0, 0, xs, NULL);
        CHECK(n == n0);
        CHECK(memcmp(xs, ref, n0 * sizeof(double)) == 0);
        /* a batch spreads: its first points are distinct */
        for (unsigned i = 0; i < batch; i++)
            for (unsigned j = i + 1; j < batch; j++)
                CHECK(ref[i] != ref[j]);
    }
}

TEST(resume_from_finished_slots)
{
    /* stop mid-search, forget the pending slots (as a server that kept only
     * finished results), plan again: the same x for the forgotten slots */
    dust_search_spec sp = spec(30, 3, 0.001);
    dust_search_slot sl[30];
    memset(sl, 0, sizeof sl);
    char msg[256];
    dust_search_plan_out o;
    for (int round = 0; round < 8; round++) {
        CHECK(dust_search_plan(&sp, sl, 30, &o, msg, sizeof msg) == DUST_SEARCH_OK);
        for (unsigned i = 0; i < o.n_new; i++) {
            sl[o.first_new + i].x = o.x[i];
            sl[o.first_new + i].state = DUST_SEARCH_PENDING;
        }
        for (unsigned k = 0; k < 30; k++)
            if (sl[k].state == DUST_SEARCH_PENDING) {
                sl[k].state = outcome(k, sl[k].x, 0);
                break;
            }
    }
    CHECK(dust_search_plan(&sp, sl, 30, &o, msg, sizeof msg) == DUST_SEARCH_OK);
    for (unsigned i = 0; i < o.n_new; i++) {
        sl[o.first_new + i].x = o.x[i];
        sl[o.first_new + i].state = DUST_SEARCH_PENDING;
    }
    unsigned n_chosen = o.n_chosen;
    dust_search_slot fin[30];
    memcpy(fin, sl, sizeof fin);
    unsigned first_pending = 30;
    for (unsigned k = 0; k < 30; k++)
        if (fin[k].state == DUST_SEARCH_PENDING) {
            if (k < first_pending)
                first_pending = k;
        }
    CHECK(first_pending < n_chosen);
    for (unsigned k = first_pending; k < 30; k++) /* from the first pending slot on: forgotten */
        fin[k].state = DUST_SEARCH_UNCHOSEN;
    dust_search_plan_out r;
    CHECK(dust_search_plan(&sp, fin, 30, &r, msg, sizeof msg) == DUST_SEARCH_OK);
    CHECK(r.first_new == first_pending);
    CHECK(r.n_chosen == n_chosen);
    for (unsigned i = 0; i < r.n_new; i++)
        CHECK(r.x[i] == sl[first_pending + i].x);
    /* planning again with nothing new chooses nothing */
    CHECK(dust_search_plan(&sp, sl, 30, &o, msg, sizeof msg) == DUST_SEARCH_OK);
    CHECK(o.n_new == 0);
    CHECK(o.phase == DUST_SEARCH_SEARCHING && !o.done);
}

TEST(first_batch_from_prior)
{
    dust_search_spec sp = spec(10, 3, 0.02);
    dust_search_plan_out o;
    CHECK(dust_search_plan(&sp, NULL, 0, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 3 && o.first_new == 0 && o.n_chosen == 3 && o.n_finished == 0);
    CHECK(o.phase == DUST_SEARCH_SEARCHING && !o.done);
    for (unsigned i = 0; i < 3; i++) {
        CHECK(o.x[i] >= 0.4 && o.x[i] <= 0.7);
        CHECK(o.x[i] == dust_search_round(&sp, o.x[i])); /* on the rounding grid */
    }
    /* nothing finished: nothing more */
    dust_search_slot sl[3] = {{o.x[0], DUST_SEARCH_PENDING}, {o.x[1], DUST_SEARCH_PENDING},
                              {o.x[2], DUST_SEARCH_PENDING}};
    dust_search_plan_out p;
    CHECK(dust_search_plan(&sp, sl, 3, &p, NULL, 0) == DUST_SEARCH_OK);
    CHECK(p.n_new == 0 && p.n_chosen == 3 && p.phase == DUST_SEARCH_SEARCHING);
    /* slot 2 finishing first changes nothing: slot 4 waits for slot 1 */
    sl[1].state = DUST_SEARCH_SUCCESS;
    CHECK(dust_search_plan(&sp, sl, 3, &p, NULL, 0) == DUST_SEARCH_OK);
    CHECK(p.n_new == 0);
    sl[0].state = DUST_SEARCH_FAILURE;
    CHECK(dust_search_plan(&sp, sl, 3, &p, NULL, 0) == DUST_SEARCH_OK);
    CHECK(p.n_new == 2 && p.first_new == 3); /* slots 4 and 5 (m = 1, 2) */
}

TEST(budget_stops)
{
    dust_search_spec sp = spec(3, 2, 1e-9);
    dust_search_slot sl[3];
    memset(sl, 0, sizeof sl);
    dust_search_plan_out o;
    CHECK(dust_search_plan(&sp, sl, 3, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 2);
    sl[0] = (dust_search_slot){o.x[0], DUST_SEARCH_SUCCESS};
    sl[1] = (dust_search_slot){o.x[1], DUST_SEARCH_PENDING};
    CHECK(dust_search_plan(&sp, sl, 3, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 1 && o.first_new == 2);
    CHECK(o.phase == DUST_SEARCH_STOP_BUDGET && !o.done);
    sl[2] = (dust_search_slot){o.x[0], DUST_SEARCH_FAILURE};
    CHECK(dust_search_plan(&sp, sl, 3, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 0 && o.phase == DUST_SEARCH_STOP_BUDGET && !o.done); /* slot 2 still runs */
    sl[1].state = DUST_SEARCH_VOID;
    CHECK(dust_search_plan(&sp, sl, 3, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.done && o.n_finished == 3 && o.n_chosen == 3);
    /* batch = budget: everything at once */
    sp = spec(4, 4, 1e-9);
    CHECK(dust_search_plan(&sp, NULL, 0, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 4 && o.phase == DUST_SEARCH_STOP_BUDGET && !o.done);
    for (unsigned i = 0; i < 4; i++)
        for (unsigned j = i + 1; j < 4; j++)
            CHECK(o.x[i] != o.x[j]);
}

TEST(precision_stops)
{
    /* a precision the prior almost meets: one outcome meets it at m = 1 (with
     * the direction known a priori: of an unknown one, one outcome says nothing) */
    dust_search_spec sp = spec(10, 2, 0.3 / sqrt(12.0) * 0.999);
    sp.p_falling = 0.9;
    dust_search_plan_out o;
    CHECK(dust_search_plan(&sp, NULL, 0, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 2); /* m = 0: no check before the first outcome */
    dust_search_slot sl[2] = {{o.x[0], DUST_SEARCH_SUCCESS}, {o.x[1], DUST_SEARCH_PENDING}};
    dust_search_summary s;
    CHECK(dust_search_posterior(&sp, sl, 1, &s, NULL, NULL, 0) == DUST_SEARCH_OK);
    CHECK(s.sd <= sp.precision);
    CHECK(dust_search_plan(&sp, sl, 2, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == 0 && o.phase == DUST_SEARCH_STOP_PRECISION && o.stop_m == 1 && !o.done);
    sl[1].state = DUST_SEARCH_FAILURE;
    CHECK(dust_search_plan(&sp, sl, 2, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_STOP_PRECISION && o.stop_m == 1 && o.done);
    /* a void slot does not reach precision: no outcome, the prior's sd */
    sl[0].state = DUST_SEARCH_VOID;
    sl[1].state = DUST_SEARCH_PENDING;
    CHECK(dust_search_plan(&sp, sl, 2, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_SEARCHING && o.n_new == 1 && o.first_new == 2);
    /* a whole search to precision: its final posterior at stop_m meets it */
    sp = spec(40, 2, 0.015);
    double xs[40];
    dust_search_plan_out last;
    unsigned n = run_search(&sp, 0, 0, xs, &last);
    CHECK(last.done);
    CHECK(last.phase == DUST_SEARCH_STOP_PRECISION);
    CHECK(last.stop_m + sp.batch - 1 == n); /* the batch - 1 in flight at the stop still ran */
    CHECK(n < 40);
}

/* The R_agg/r1 = 10 group of the real phi_crit search (docs/search.md):
 * its first 10 slots, as chosen and as they came out -- every run at
 * phi <= 0.4963 stuck, every run at phi >= 0.5022 bounced.  Separable
 * outcomes put sigma at its floor, and the precision rule stopped there
 * (sd 0.015 <= 0.02); 24 + 24 later runs at phi 0.50 and 0.52 stuck 17 of
 * 24 each, so the transition is wide.  min_runs (default 16) keeps such a
 * group searching. */
static const double r10_x[10] = {0.4007462686, 0.5380597014999999, 0.6156716419, 0.46641791050000003, 0.4962686566,
                                  0.5171641792, 0.5320895521,       0.502238806,  0.49029850750000004, 0.47835820900000003};
static const int r10_stuck[10] = {1, 0, 0, 1, 1, 0, 0, 0, 1, 1};

TEST(min_runs_guards_separable_outcomes)
{
    dust_search_spec sp;
    dust_search_spec_init(&sp);
    CHECK(sp.min_runs == DUST_SEARCH_DEFAULT_MIN_RUNS && DUST_SEARCH_DEFAULT_MIN_RUNS == 16);
    sp.lo = 0.40, sp.hi = 0.70, sp.budget = 40, sp.batch = 2, sp.precision = 0.02;
    dust_search_slot sl[40];
    memset(sl, 0, sizeof sl);
    for (int k = 0; k < 10; k++)
        sl[k] = (dust_search_slot){r10_x[k], r10_stuck[k] ? DUST_SEARCH_SUCCESS : DUST_SEARCH_FAILURE};
    dust_search_summary s;
    CHECK(dust_search_posterior(&sp, sl, 10, &s, NULL, NULL, 0) == DUST_SEARCH_OK);
    CHECK(s.sd <= sp.precision); /* what fooled the rule */
    dust_search_plan_out o;
    /* without the guard: stopped on precision, as the real search did */
    sp.min_runs = 0;
    CHECK(dust_search_plan(&sp, sl, 10, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_STOP_PRECISION && o.done && o.n_new == 0);
    /* with it: two more slots, chosen from the same outcomes */
    sp.min_runs = 16;
    CHECK(dust_search_plan(&sp, sl, 10, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_SEARCHING && !o.done && o.n_new == 2 && o.first_new == 10);
    CHECK(o.x[0] > 0.45 && o.x[0] < 0.55); /* near the gap between the outcomes */
    /* the guard counts outcomes, not slots: void slots do not count */
    dust_search_spec sv = spec(30, 1, 0.3 / sqrt(12.0) * 0.999);
    sv.p_falling = 0.9;
    sv.min_runs = 3;
    dust_search_slot v[4] = {{0.5, DUST_SEARCH_SUCCESS}, {0.6, DUST_SEARCH_VOID}, {0.55, DUST_SEARCH_VOID}};
    CHECK(dust_search_plan(&sv, v, 3, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_SEARCHING && o.n_new == 1 && o.first_new == 3);
    v[3] = (dust_search_slot){o.x[0], DUST_SEARCH_FAILURE};
    dust_search_slot w[5];
    memcpy(w, v, sizeof v);
    CHECK(dust_search_plan(&sv, w, 4, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_SEARCHING && o.n_new == 1); /* 2 outcomes of 3 */
    w[4] = (dust_search_slot){o.x[0], DUST_SEARCH_SUCCESS};
    CHECK(dust_search_plan(&sv, w, 5, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.phase == DUST_SEARCH_STOP_PRECISION && o.stop_m == 5 && o.done);
    /* min_runs above the budget: only the budget stops */
    sv = spec(4, 1, 0.3 / sqrt(12.0) * 0.999);
    sv.p_falling = 0.9;
    sv.min_runs = 1000;
    CHECK(dust_search_check(&sv, NULL, 0) == DUST_SEARCH_OK);
    double xs[4];
    dust_search_plan_out last;
    CHECK(run_search(&sv, 0, 0, xs, &last) == 4 && last.phase == DUST_SEARCH_STOP_BUDGET);
}

TEST(void_slots)
{
    /* with voids: still deterministic over finish orders, and budget-bound */
    dust_search_spec sp = spec(25, 2, 0.01);
    double a[25], b[25];
    dust_search_plan_out oa, ob;
    unsigned na = run_search(&sp, 0, 1, a, &oa), nb = run_search(&sp, 3, 1, b, &ob);
    CHECK(na == nb && memcmp(a, b, na * sizeof(double)) == 0);
    CHECK(oa.done);
    /* every slot void: the budget is spent, nothing learnt */
    sp = spec(5, 1, 0.01);
    dust_search_slot sl[5];
    memset(sl, 0, sizeof sl);
    dust_search_plan_out o;
    double first = -1;
    for (int i = 0; i < 10; i++) {
        CHECK(dust_search_plan(&sp, sl, 5, &o, NULL, 0) == DUST_SEARCH_OK);
        if (o.n_new) {
            if (first < 0)
                first = o.x[0];
            CHECK(o.x[0] == first); /* a void teaches nothing: the same point again */
            sl[o.first_new] = (dust_search_slot){o.x[0], DUST_SEARCH_VOID};
        }
        if (o.done)
            break;
    }
    CHECK(o.done && o.phase == DUST_SEARCH_STOP_BUDGET && o.n_chosen == 5);
}

static double cost_pow(double x, void *ctx) { return pow(x, *(double *)ctx); }
static double cost_bad(double x, void *ctx)
{
    (void)ctx;
    return x > 0.6 ? 0.0 : 1.0;
}

TEST(cost_weight_moves_points)
{
    /* the first point goes to an end of the range (where one outcome tells the
     * direction): a cost rising steeply with x takes the low end, one falling the high end */
    dust_search_spec sp = spec(10, 1, 0.01);
    dust_search_plan_out plain, up, down;
    CHECK(dust_search_plan(&sp, NULL, 0, &plain, NULL, 0) == DUST_SEARCH_OK);
    CHECK(plain.n_new == 1);
    double pw = 12;
    sp.cost = cost_pow;
    sp.cost_ctx = &pw;
    CHECK(dust_search_plan(&sp, NULL, 0, &down, NULL, 0) == DUST_SEARCH_OK);
    pw = -12;
    CHECK(dust_search_plan(&sp, NULL, 0, &up, NULL, 0) == DUST_SEARCH_OK);
    CHECK(down.x[0] < 0.45 && up.x[0] > 0.65);
    /* a bad cost is refused naming the field */
    sp.cost = cost_bad;
    char msg[256];
    CHECK(dust_search_plan(&sp, NULL, 0, &up, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.cost", 11) == 0);
}

TEST(cheap_certain_points_do_not_win)
{
    /* a sequential search against a sharp step at 0.55 whose runs cost x^-24
     * (the high end 700 times cheaper than the low): once the high end is
     * known to fail, a run there tells almost nothing, and the chooser must
     * not go back to it because it is cheap (search.c's GAIN_FLOOR; without
     * it 8 of the first 16 runs went to x = 0.699) */
    dust_search_spec sp = spec(20, 1, 0.001);
    double pw = -24;
    sp.cost = cost_pow;
    sp.cost_ctx = &pw;
    dust_search_slot sl[20];
    memset(sl, 0, sizeof sl);
    unsigned n = 0, at_top = 0;
    char msg[256];
    for (int it = 0; it < 16; it++) {
        dust_search_plan_out o;
        CHECK(dust_search_plan(&sp, sl, n, &o, msg, sizeof msg) == DUST_SEARCH_OK);
        CHECK(o.n_new == 1);
        if (o.n_new != 1)
            break;
        sl[n].x = o.x[0];
        sl[n].state = o.x[0] < 0.55 ? DUST_SEARCH_SUCCESS : DUST_SEARCH_FAILURE;
        at_top += o.x[0] > 0.69;
        n++;
    }
    CHECK(at_top <= 3);
}

TEST(bad_slot_lists)
{
    dust_search_spec sp = spec(5, 2, 0.01);
    char msg[256];
    dust_search_plan_out o;
    memset(&o, 0x5a, sizeof o);
    dust_search_plan_out before = o;
    dust_search_slot gap[3] = {{0.5, DUST_SEARCH_SUCCESS}, {0, DUST_SEARCH_UNCHOSEN}, {0.6, DUST_SEARCH_PENDING}};
    CHECK(dust_search_plan(&sp, gap, 3, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.slots[2].state", 21) == 0);
    CHECK(memcmp(&o, &before, sizeof o) == 0); /* untouched */
    dust_search_slot out[1] = {{0.71, DUST_SEARCH_SUCCESS}};
    CHECK(dust_search_plan(&sp, out, 1, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.slots[0].x", 17) == 0);
    dust_search_slot nan1[1] = {{NAN, DUST_SEARCH_PENDING}};
    CHECK(dust_search_posterior(&sp, nan1, 1, &(dust_search_summary){0}, NULL, msg, sizeof msg) ==
          DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.slots[0].x", 17) == 0);
    dust_search_slot six[6];
    memset(six, 0, sizeof six);
    CHECK(dust_search_plan(&sp, six, 6, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.slots", 12) == 0);
    dust_search_slot bad[1] = {{0.5, (dust_search_state)9}};
    CHECK(dust_search_plan(&sp, bad, 1, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.slots[0].state", 21) == 0);
    CHECK(memcmp(&o, &before, sizeof o) == 0);
}

TEST(rounding)
{
    dust_search_spec sp = spec(5, 1, 0.01);
    CHECK(dust_search_round(&sp, 0.3) == 0.4);
    CHECK(dust_search_round(&sp, 0.9) == 0.7);
    CHECK(isnan(dust_search_round(&sp, NAN)));
    double x = dust_search_round(&sp, 0.5512345678912345);
    CHECK(fabs(x - 0.5512345678912345) <= 0.3e-9);
    CHECK(dust_search_round(&sp, x) == x); /* idempotent */
    CHECK(strcmp(dust_search_phase_name(DUST_SEARCH_STOP_PRECISION), "precision") == 0);
    CHECK(strcmp(dust_search_state_name(DUST_SEARCH_VOID), "void") == 0);
}

int main(void)
{
    RUN(finish_order_does_not_matter);
    RUN(resume_from_finished_slots);
    RUN(first_batch_from_prior);
    RUN(budget_stops);
    RUN(precision_stops);
    RUN(min_runs_guards_separable_outcomes);
    RUN(void_slots);
    RUN(cost_weight_moves_points);
    RUN(cheap_certain_points_do_not_win);
    RUN(bad_slot_lists);
    RUN(rounding);
    return test_summary();
}
