/*
 * test_campaign_search.c -- the search block of a campaign file
 * (proto/campaign.c, campaign.h "Threshold search"): parsing, its slots
 * (ids, seeds), the scene of a slot for a chosen x, and refusals that name
 * the field.
 *
 * What it proves:
 *   - examples/campaigns/pair-stick-search.json parses (two groups of 16 slots);
 *   - the example of issue 20 parses: four groups (the points of vary),
 *     budget 40 slots each with the ids "<name>-p<g>-r<k>" and the seeds of a
 *     grid campaign with runs = budget (proto_campaign_seed of the group's
 *     point text and k), scene_json NULL (not chosen), x NaN; the defaults
 *     (target 0.5, batch 1, success sticking only, pooled false);
 *   - proto_campaign_slot: the slot's scene with the key set to x (rounded
 *     to the grid of the range, idempotently, written exactly), the slot's
 *     seed, the group's varied value; the same x gives the same text; a pair
 *     search has no seeds and no "seed" in its scenes; x outside the range is
 *     clamped; NaN refused;
 *   - proto_campaign_search_outcome: the success classes; proto_campaign_search_cost
 *     grows with the filling factor and the size and is a pure function;
 *   - every bad block refused with DUST_EINVAL, *out untouched, and a message
 *     naming the field: unknown key, non-numeric key, setup.seed, a run
 *     option, range outside the key's limits, lo >= hi, budget 0 (and too
 *     large), batch > budget, target outside (0, 1), precision <= 0 or wider
 *     than the range, search.key also in vary, search.key set in the scene,
 *     vary.runs beside search, bad success lists, pooled without one positive
 *     numeric varied key, groups x budget over the campaign limit, and a
 *     group whose scene is refused at an end of the range.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "testlib.h"

#ifndef DUST_EXAMPLES_DIR
#error "DUST_EXAMPLES_DIR must point at the examples/ folder"
#endif

static proto_campaign *parse_ok(const char *text)
{
    proto_campaign *c = NULL;
    char err[1024];
    dust_status st = proto_campaign_parse(text, strlen(text), &c, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "parse failed: %s\n", err);
    CHECK(st == DUST_OK && c != NULL);
    return c;
}

/* Refused with EINVAL, the message containing both fragments, *out untouched. */
static void refused(const char *text, const char *want1, const char *want2)
{
    proto_campaign *sentinel = (proto_campaign *)(uintptr_t)0x1234;
    proto_campaign *c = sentinel;
    char err[1024] = "";
    dust_status st = proto_campaign_parse(text, strlen(text), &c, err, sizeof err);
    bool ok = st == DUST_EINVAL && c == sentinel && strstr(err, want1) != NULL &&
              (want2 == NULL || strstr(err, want2) != NULL);
    if (!ok)
        fprintf(stderr, "  input: %s\n  status %d, message: %s\n  wanted: '%s' '%s'\n", text, (int)st, err, want1,
                want2 ? want2 : "");
    CHECK(ok);
    if (st == DUST_OK && c != sentinel)
        proto_campaign_destroy(&c);
}

#define PHI_CRIT                                                                                              \
    "{ \"name\": \"phi-crit\","                                                                               \
    "  \"scene\": { \"material\": \"ice\", \"effects\": { \"damping\": \"none\" },"                           \
    "             \"setup\": { \"kind\": \"collision\", \"relative_velocity\": 5.0,"                          \
    "                        \"aggregate\": { \"method\": \"cpe\" } } },"                                     \
    "  \"vary\":   { \"setup.aggregate.radius_over_r1\": [8, 10, 12, 14] },"                                  \
    "  \"search\": { \"key\": \"setup.aggregate.filling_factor\", \"range\": [0.40, 0.70],"                   \
    "              \"target\": 0.5, \"budget\": 40, \"batch\": 2, \"precision\": 0.02 } }"

TEST(issue_example_parses)
{
    proto_campaign *c = parse_ok(PHI_CRIT);
    if (c == NULL)
        return;
    const proto_campaign_search *s = &c->search;
    CHECK(s->on && strcmp(s->key, "setup.aggregate.filling_factor") == 0);
    CHECK(s->lo == 0.40 && s->hi == 0.70 && s->target == 0.5 && s->budget == 40 && s->batch == 2);
    CHECK(s->precision == 0.02 && s->success == (1u << DUST_OUTCOME_STICKING) && !s->pooled);
    CHECK(s->min_runs == PROTO_CAMPAIGN_SEARCH_MIN_RUNS && PROTO_CAMPAIGN_SEARCH_MIN_RUNS == 16);
    CHECK(c->n_points == 4 && c->runs_per_point == 40 && c->n_runs == 160);
    CHECK(c->point_scenes != NULL);
    uint64_t base = proto_campaign_hash("phi-crit");
    const char *sizes[4] = {"8", "10", "12", "14"};
    for (size_t p = 0; p < 4; p++) {
        char identity[80];
        snprintf(identity, sizeof identity, "setup.aggregate.radius_over_r1=%s\n", sizes[p]);
        for (unsigned k = 1; k <= 40; k++) {
            const proto_campaign_run *r = &c->runs[p * 40 + (k - 1)];
            char id[80];
            snprintf(id, sizeof id, "phi-crit-p%zu-r%u", p, k);
            CHECK(strcmp(r->id, id) == 0 && r->point == p && r->run == k);
            CHECK(proto_campaign_find_run(c, id) == r);
            CHECK(r->seed == proto_campaign_seed(base, identity, k) && r->seed != 0);
            CHECK(r->scene_json == NULL && isnan(r->x));
            /* estimates: the group's scene at lo */
            CHECK(r->resolved.collision.aggregate.filling_factor == 0.40);
            CHECK(r->resolved.collision.aggregate.radius_over_r1 == atof(sizes[p]));
        }
    }
    CHECK(proto_campaign_find_run(c, "phi-crit-p0-r41") == NULL);
    CHECK(proto_campaign_search_outcome(c, "sticking") == 1);
    CHECK(proto_campaign_search_outcome(c, "bouncing") == 0);
    CHECK(proto_campaign_search_outcome(c, "fragmentation") == 0);
    CHECK(proto_campaign_search_outcome(c, "") == -1 && proto_campaign_search_outcome(c, "maybe") == -1);

    /* a slot's scene for a chosen x */
    proto_campaign_run r, again;
    char err[1024];
    CHECK(proto_campaign_slot(c, 2 * 40 + 4, 0.55, &r, err, sizeof err) == DUST_OK);
    CHECK(strcmp(r.id, "phi-crit-p2-r5") == 0 && r.point == 2 && r.run == 5 && r.seed == c->runs[84].seed);
    CHECK(r.x == proto_campaign_search_round(c, 0.55) && fabs(r.x - 0.55) < 1e-9);
    CHECK(r.scene_json != NULL && strstr(r.scene_json, "\"filling_factor\":") != NULL);
    CHECK(r.scene.collision.aggregate.filling_factor == r.x && r.scene.collision.aggregate.radius_over_r1 == 12);
    CHECK(r.scene.collision.seed == r.seed && r.resolved.collision.seed == r.seed);
    CHECK(proto_campaign_slot(c, 84, r.x, &again, err, sizeof err) == DUST_OK);
    CHECK(strcmp(again.scene_json, r.scene_json) == 0);
    proto_campaign_run_clear(&again);
    CHECK(again.scene_json == NULL);
    /* rounding: onto the grid, idempotent, clamped */
    double y = 0.4 + 0.3 * 0.123456789123;
    double ry = proto_campaign_search_round(c, y);
    CHECK(ry == proto_campaign_search_round(c, ry) && fabs(ry - y) <= 0.3e-9);
    double q = (0.70 - 0.40) * 1e-9; /* dust_search_round's arithmetic (search/search.c) */
    CHECK(ry == 0.4 + nearbyint((y - 0.4) / q) * q);
    CHECK(proto_campaign_search_round(c, 0.1) == 0.40 && proto_campaign_search_round(c, 0.9) == 0.70);
    CHECK(isnan(proto_campaign_search_round(c, NAN)));
    CHECK(proto_campaign_slot(c, 0, NAN, &again, err, sizeof err) == DUST_EINVAL && strstr(err, "campaign.search"));
    CHECK(proto_campaign_slot(c, 160, 0.5, &again, err, sizeof err) == DUST_EINVAL);
    proto_campaign_run_clear(&r);
    /* the chooser's cost: N x steps, more particles at a higher filling factor and a larger size; pure */
    double c_lo = proto_campaign_search_cost(c, 3, 0.40), c_hi = proto_campaign_search_cost(c, 3, 0.70);
    CHECK(c_lo > 1 && c_hi > c_lo && proto_campaign_search_cost(c, 0, 0.40) < c_lo);
    CHECK(proto_campaign_search_cost(c, 3, 0.40) == c_lo);
    proto_campaign_destroy(&c);
}

#define PAIR_SCENE "\"scene\":{\"setup\":{\"kind\":\"pair\"}}"

TEST(pair_search_without_vary)
{
    proto_campaign *c = parse_ok("{\"name\":\"pv\"," PAIR_SCENE ",\"search\":{\"key\":\"setup.relative_velocity\","
                                 "\"range\":[1,20],\"budget\":6,\"batch\":3,\"precision\":0.5,\"target\":0.3,"
                                 "\"success\":[\"sticking\",\"fragmentation\"]}}");
    if (c == NULL)
        return;
    CHECK(c->n_keys == 0 && c->n_points == 1 && c->n_runs == 6 && c->search.batch == 3 && c->search.target == 0.3);
    CHECK(c->search.min_runs == 6); /* the default, min(16, budget) */
    CHECK(proto_campaign_search_outcome(c, "fragmentation") == 1 && proto_campaign_search_outcome(c, "bouncing") == 0);
    for (size_t i = 0; i < 6; i++) {
        char id[40];
        snprintf(id, sizeof id, "pv-p0-r%zu", i + 1);
        CHECK(strcmp(c->runs[i].id, id) == 0 && c->runs[i].seed == 0);
    }
    proto_campaign_run r;
    char err[1024];
    CHECK(proto_campaign_slot(c, 3, 4.5, &r, err, sizeof err) == DUST_OK);
    char want[120];
    snprintf(want, sizeof want, "{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":%.17g}}", r.x);
    CHECK(fabs(r.x - 4.5) <= 19e-9 && strcmp(r.scene_json, want) == 0);
    CHECK(r.scene.kind == DUST_SETUP_PAIR && r.scene.pair.relative_velocity == r.x);
    proto_campaign_run_clear(&r);
    proto_campaign_destroy(&c);
}

#define COLL "\"scene\":{\"setup\":{\"kind\":\"collision\",\"aggregate\":{\"filling_factor\":0.4}}}"
#define VARY "\"vary\":{\"setup.aggregate.radius_over_r1\":[4,5]}"
#define S(body) "{\"name\":\"s\"," COLL "," VARY ",\"search\":{" body "}}"
#define OKS "\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":10,\"precision\":1"

TEST(bad_blocks_are_refused)
{
    /* sanity: the good block parses */
    proto_campaign *c = parse_ok(S(OKS));
    proto_campaign_destroy(&c);
    refused("{\"name\":\"s\"," COLL "," VARY ",\"search\":[1]}", "campaign.search must be an object", NULL);
    refused(S(OKS ",\"colour\":1"), "campaign.search: unknown key 'colour'", "known: key, range");
    refused(S(OKS ",\"budget\":3"), "campaign.search: duplicate key 'budget'", NULL);
    /* key */
    refused(S("\"range\":[1,50],\"budget\":10,\"precision\":1"), "campaign.search.key is required", NULL);
    refused(S("\"key\":\"setup.speed\",\"range\":[1,50],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'setup.speed' is not a scene key", NULL);
    refused(S("\"key\":\"setup.kind\",\"range\":[1,50],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'setup.kind' is not a real-valued key", NULL);
    refused(S("\"key\":\"effects.damping\",\"range\":[1,50],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'effects.damping' is not a real-valued key", NULL);
    refused(S("\"key\":\"setup.aggregate.n_particles\",\"range\":[1,50],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'setup.aggregate.n_particles'", "integers");
    refused(S("\"key\":\"setup.seed\",\"range\":[1,50],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'setup.seed' cannot be searched", NULL);
    refused(S("\"key\":\"checkpoint.every_seconds\",\"range\":[1,50],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'checkpoint.every_seconds' is a run option", NULL);
    refused(S("\"key\":7,\"range\":[1,50],\"budget\":10,\"precision\":1"), "campaign.search.key must be a string",
            NULL);
    refused(S("\"key\":\"setup.aggregate.radius_over_r1\",\"range\":[3,9],\"budget\":10,\"precision\":1"),
            "campaign.search.key: 'setup.aggregate.radius_over_r1' is also varied",
            "campaign.vary.setup.aggregate.radius_over_r1");
    refused("{\"name\":\"s\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"relative_velocity\":3,\"aggregate\":"
            "{\"filling_factor\":0.4}}}," VARY ",\"search\":{" OKS "}}",
            "campaign.scene.setup.relative_velocity is searched", NULL);
    /* range */
    refused(S("\"key\":\"setup.relative_velocity\",\"budget\":10,\"precision\":1"), "campaign.search.range is required",
            NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1],\"budget\":10,\"precision\":1"),
            "campaign.search.range must be [lo, hi]", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[5,5],\"budget\":10,\"precision\":1"),
            "campaign.search.range: lo must be below hi, got [5, 5]", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,20000],\"budget\":10,\"precision\":1"),
            "campaign.search.range: [1, 20000] is outside the limits of setup.relative_velocity", "10000");
    refused(S("\"key\":\"setup.aggregate.filling_factor\",\"range\":[0.3,0.9],\"budget\":10,\"precision\":0.01"),
            "campaign.search.range: [0.3, 0.9] is outside the limits of setup.aggregate.filling_factor", NULL);
    /* budget, batch */
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":0,\"precision\":1"),
            "campaign.search.budget: must be an integer in [1, 1000], got 0", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":1001,\"precision\":1"),
            "campaign.search.budget: must be an integer in [1, 1000], got 1001", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":2.5,\"precision\":1"),
            "campaign.search.budget: must be an integer", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"precision\":1"),
            "campaign.search.budget is required", NULL);
    refused(S(OKS ",\"min_runs\":11"), "campaign.search.min_runs: must be an integer in [0, 10], got 11", NULL);
    refused(S(OKS ",\"min_runs\":-1"), "campaign.search.min_runs: must be an integer in [0, 10], got -1", NULL);
    refused(S(OKS ",\"batch\":11"), "campaign.search.batch: must be an integer in [1, 10], got 11", NULL);
    refused(S(OKS ",\"batch\":0"), "campaign.search.batch: must be an integer in [1, 10], got 0", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":100,\"precision\":1,\"batch\":33"),
            "campaign.search.batch: must be an integer in [1, 32], got 33", NULL);
    /* target, precision */
    refused(S(OKS ",\"target\":1"), "campaign.search.target: must be a number in (0, 1), got 1", NULL);
    refused(S(OKS ",\"target\":\"half\""), "campaign.search.target: must be a number in (0, 1), got a string", NULL);
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":10,\"precision\":0"),
            "campaign.search.precision: must be a number in (0, 49)", "got 0");
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":10,\"precision\":60"),
            "campaign.search.precision: must be a number in (0, 49)", "got 60");
    refused(S("\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":10"),
            "campaign.search.precision is required", NULL);
    /* success, pooled */
    refused(S(OKS ",\"success\":[]"), "campaign.search.success must be a non-empty list", NULL);
    refused(S(OKS ",\"success\":[\"sticky\"]"), "campaign.search.success[0]: 'sticky' is not an outcome class", NULL);
    refused(S(OKS ",\"success\":[\"sticking\",\"sticking\"]"), "campaign.search.success[1]: 'sticking' appears twice",
            NULL);
    refused(S(OKS ",\"success\":[\"sticking\",\"bouncing\",\"fragmentation\"]"),
            "campaign.search.success: every outcome class", NULL);
    refused(S(OKS ",\"pooled\":1"), "campaign.search.pooled must be true or false", NULL);
    refused("{\"name\":\"s\"," COLL ",\"vary\":{\"setup.aggregate.radius_over_r1\":[4]},\"search\":{" OKS
            ",\"pooled\":true}}",
            "campaign.search.pooled: the pooled fit needs at least two values", NULL);
    refused("{\"name\":\"s\"," COLL ",\"vary\":{\"setup.aggregate.radius_over_r1\":[4,5],"
            "\"setup.aggregate.coordination_number\":[2,3]},\"search\":{" OKS ",\"pooled\":true}}",
            "campaign.search.pooled", "exactly one varied key");
    c = parse_ok("{\"name\":\"s\"," COLL "," VARY ",\"search\":{" OKS ",\"pooled\":true}}");
    CHECK(c != NULL && c->search.pooled);
    proto_campaign_destroy(&c);
    /* vary.runs beside search; the size */
    refused("{\"name\":\"s\"," COLL ",\"vary\":{\"setup.aggregate.radius_over_r1\":[4,5],\"runs\":2},\"search\":{" OKS
            "}}",
            "campaign.vary.runs cannot be used with campaign.search", NULL);
    refused("{\"name\":\"s\"," COLL ",\"vary\":{\"setup.aggregate.radius_over_r1\":{\"from\":4,\"to\":14,\"count\":11}},"
            "\"search\":{\"key\":\"setup.relative_velocity\",\"range\":[1,50],\"budget\":1000,\"precision\":1}}",
            "campaign.search.budget: 11 groups x 1000 runs = 11000 runs", "limit of 10000");
    /* a group refused at an end of the range: named with the group and the end */
    refused("{\"name\":\"s\",\"scene\":{\"setup\":{\"kind\":\"pair\"}},\"search\":{\"key\":"
            "\"setup.aggregate.filling_factor\",\"range\":[0.3,0.5],\"budget\":4,\"precision\":0.01}}",
            "campaign.search.range: group 0 (the scene) at setup.aggregate.filling_factor = 0.3 (range lo)",
            "scene.setup");
}

TEST(example_parses)
{
    FILE *f = fopen(DUST_EXAMPLES_DIR "/campaigns/pair-stick-search.json", "rb");
    CHECK(f != NULL);
    if (f == NULL)
        return;
    static char buf[1 << 14];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    proto_campaign *c = parse_ok(buf);
    CHECK(c != NULL && c->search.on && c->n_points == 2 && c->n_runs == 32);
    proto_campaign_destroy(&c);
}

int main(void)
{
    RUN(example_parses);
    RUN(issue_example_parses);
    RUN(pair_search_without_vary);
    RUN(bad_blocks_are_refused);
    return test_summary();
}
