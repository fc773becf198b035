/*
 * test_campaign.c -- the campaign file (proto/campaign.c): expansion, seeds,
 * run ids, and refusals that name the field.
 *
 * What it proves:
 *   - examples/campaigns/size-study.json is the study of the target paper:
 *     5 sizes x 11 velocities = 55 points, 4 runs each, 220 runs, the
 *     velocities 10^(0.1 i) m/s (to 2 ulp: one pow and one division), the
 *     first key varying slowest; every run's scene decodes to that point's
 *     values with its own seed; the mini study expands and resolves too;
 *   - seeds: all 220 distinct; the same file gives the same seeds; the seed
 *     is the one written into the run's scene; another base_seed changes
 *     them all; adding a velocity to the list keeps the seeds of the points
 *     that were there (the seed depends on the point's values, not its
 *     index); runs of one point have different seeds;
 *   - run ids "<name>-p<point>-r<k>" and their look-up;
 *   - the canonical text ignores whitespace and number spelling;
 *   - every class of bad file (unknown path, empty list, a point that makes an
 *     invalid scene -- out of range, or refused physics --, 10^6 points, a
 *     duplicate key, a duplicate value, a varied key also in the scene,
 *     setup.seed, bad names, generators on non-numeric keys, runs of a pair
 *     scene, bad report keys) is refused with DUST_EINVAL, a message that
 *     names the field, and *out untouched.
 *
 * DUST_EXAMPLES_DIR is set by tests/proto/CMakeLists.txt.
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

static char *read_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return NULL;
    static char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    *len = n;
    return buf;
}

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

/* Refused with EINVAL, the message containing every `want` fragment, *out untouched. */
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

static const char *seed_of(const char *scene_json, char *buf, size_t cap)
{
    const char *p = strstr(scene_json, "\"seed\":");
    snprintf(buf, cap, "%s", p != NULL ? p + 7 : "");
    buf[strcspn(buf, ",}")] = '\0';
    return buf;
}

/* ------------------------------------------------------------ the study */

TEST(size_study_expands)
{
    size_t len;
    const char *text = read_text(DUST_EXAMPLES_DIR "/campaigns/size-study.json", &len);
    CHECK(text != NULL);
    if (text == NULL)
        return;
    proto_campaign *c = NULL;
    char err[1024];
    CHECK(proto_campaign_parse(text, len, &c, err, sizeof err) == DUST_OK);
    if (c == NULL) {
        fprintf(stderr, "%s\n", err);
        return;
    }
    CHECK(strcmp(c->name, "size-study") == 0);
    CHECK(c->n_keys == 2 && c->n_points == 55 && c->runs_per_point == 4 && c->n_runs == 220);
    CHECK(strcmp(c->keys[0].path, "setup.aggregate.radius_over_r1") == 0);
    CHECK(strcmp(c->keys[1].path, "setup.relative_velocity") == 0);
    CHECK(c->group_key == 0 && c->x_key == 1);
    const double sizes[5] = {30, 40, 50, 60, 70};
    for (size_t p = 0; p < 55; p++) {
        size_t i = p % 11, s = p / 11;
        CHECK(proto_campaign_number(c, p, 0) == sizes[s]);
        /* 10^(0.1 i): one pow and one division, 2 ulp */
        CHECK_CLOSE(proto_campaign_number(c, p, 1), pow(10.0, 0.1 * (double)i), 4.5e-16);
        for (unsigned k = 1; k <= 4; k++) {
            const proto_campaign_run *r = &c->runs[p * 4 + (k - 1)];
            char id[80];
            snprintf(id, sizeof id, "size-study-p%02zu-r%u", p, k);
            CHECK(strcmp(r->id, id) == 0 && r->point == p && r->run == k);
            CHECK(proto_campaign_find_run(c, id) == r);
            CHECK(r->scene.kind == DUST_SETUP_COLLISION);
            CHECK(r->scene.collision.aggregate.radius_over_r1 == sizes[s]);
            CHECK(r->scene.collision.relative_velocity == proto_campaign_number(c, p, 1));
            CHECK(r->scene.collision.aggregate.filling_factor == 0.4);
            CHECK(r->scene.collision.seed == r->seed && r->seed != 0 && r->seed < (UINT64_C(1) << 53));
            char sb[40], want[40];
            snprintf(want, sizeof want, "%llu", (unsigned long long)r->seed);
            CHECK(strcmp(seed_of(r->scene_json, sb, sizeof sb), want) == 0);
            /* resolved: every default filled in (the stopping rule of §16) */
            CHECK(isfinite(r->resolved.stop.max_time) && r->resolved.stop.max_time > 0);
        }
    }
    CHECK(proto_campaign_find_run(c, "size-study-p55-r1") == NULL);
    CHECK(proto_campaign_find_run(c, "size-study-p00-r5") == NULL);
    CHECK(proto_campaign_find_run(c, "size-study-p0-r1") == NULL);
    CHECK(proto_campaign_find_run(c, "other-p00-r1") == NULL);

    /* every seed distinct; the same text gives the same seeds */
    for (size_t a = 0; a < c->n_runs; a++)
        for (size_t b = a + 1; b < c->n_runs; b++)
            if (c->runs[a].seed == c->runs[b].seed) {
                fprintf(stderr, "same seed: %s %s\n", c->runs[a].id, c->runs[b].id);
                CHECK(false);
            }
    proto_campaign *again = parse_ok(text);
    for (size_t i = 0; again != NULL && i < c->n_runs; i++) {
        CHECK(again->runs[i].seed == c->runs[i].seed);
        CHECK(strcmp(again->runs[i].scene_json, c->runs[i].scene_json) == 0);
    }
    CHECK(again != NULL && strcmp(again->text, c->text) == 0);
    proto_campaign_destroy(&again);
    proto_campaign_destroy(&c);
    CHECK(c == NULL);
}

TEST(mini_study_expands)
{
    size_t len;
    const char *text = read_text(DUST_EXAMPLES_DIR "/campaigns/mini-study.json", &len);
    CHECK(text != NULL);
    proto_campaign *c = text != NULL ? parse_ok(text) : NULL;
    CHECK(c != NULL && c->n_points == 20 && c->n_runs == 60 && strcmp(c->runs[59].id, "mini-study-p19-r3") == 0);
    CHECK(c != NULL && proto_campaign_number(c, 0, 1) == pow(10.0, 1.4) && proto_campaign_number(c, 4, 1) == 100.0);
    proto_campaign_destroy(&c);
}

static const char *study_with(char *buf, size_t cap, const char *velocities, const char *extra)
{
    snprintf(buf, cap,
             "{\"name\": \"s\", %s \"scene\": {\"setup\": {\"kind\": \"collision\", \"aggregate\": "
             "{\"filling_factor\": 0.4}}}, \"vary\": {\"setup.aggregate.radius_over_r1\": [5, 6], "
             "\"setup.relative_velocity\": %s, \"runs\": 2}}",
             extra, velocities);
    return buf;
}

TEST(seeds_follow_the_point)
{
    char a[1024], b[1024], d[1024];
    proto_campaign *c1 = parse_ok(study_with(a, sizeof a, "[10, 20]", ""));
    proto_campaign *c2 = parse_ok(study_with(b, sizeof b, "[10, 15, 20]", ""));
    proto_campaign *c3 = parse_ok(study_with(d, sizeof d, "[10, 20]", "\"base_seed\": 7,"));
    if (c1 == NULL || c2 == NULL || c3 == NULL)
        goto out;
    CHECK(c1->n_runs == 8 && c2->n_runs == 12);
    /* point (5, 20) is index 1 in c1 and index 2 in c2: same seeds */
    for (unsigned k = 0; k < 2; k++) {
        CHECK(c1->runs[1 * 2 + k].seed == c2->runs[2 * 2 + k].seed);
        CHECK(c1->runs[0 * 2 + k].seed == c2->runs[0 * 2 + k].seed); /* (5, 10) */
        CHECK(c1->runs[3 * 2 + k].seed == c2->runs[5 * 2 + k].seed); /* (6, 20) */
    }
    CHECK(c1->runs[0].seed != c1->runs[1].seed); /* two runs of one point */
    for (size_t i = 0; i < c1->n_runs; i++)
        CHECK(c3->runs[i].seed != c1->runs[i].seed); /* another base */
    /* the seed of a run is the documented rule */
    CHECK(c3->runs[3].seed ==
          proto_campaign_seed(7, "setup.aggregate.radius_over_r1=5\nsetup.relative_velocity=20\n", 2));
    CHECK(c1->runs[0].seed ==
          proto_campaign_seed(proto_campaign_hash("s"), "setup.aggregate.radius_over_r1=5\nsetup.relative_velocity=10\n", 1));
out:
    proto_campaign_destroy(&c1);
    proto_campaign_destroy(&c2);
    proto_campaign_destroy(&c3);
}

TEST(canonical_text)
{
    const char *a = "{\"name\":\"c\",\"scene\":{\"setup\":{\"kind\":\"pair\"}},\"vary\":{\"setup.relative_velocity\":[8,9.5]}}";
    const char *b = "{ \"name\": \"c\",\n  \"scene\": { \"setup\": { \"kind\": \"pair\" } },\n"
                    "  \"vary\": { \"setup.relative_velocity\": [8.0, 95e-1] } }\n";
    proto_campaign *x = parse_ok(a), *y = parse_ok(b);
    CHECK(x != NULL && y != NULL && strcmp(x->text, y->text) == 0);
    CHECK(x != NULL && x->n_runs == 2 && x->runs[0].seed == 0 && x->group_key == -1 && x->x_key == 0);
    CHECK(x != NULL && strcmp(x->runs[1].id, "c-p1-r1") == 0 && x->runs[1].scene.pair.relative_velocity == 9.5);
    proto_campaign_destroy(&x);
    proto_campaign_destroy(&y);
}

TEST(lists_of_any_value)
{
    /* a damping study: names and objects as values, a linear range */
    const char *t = "{\"name\":\"damp\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"relative_velocity\":5,"
                    "\"aggregate\":{\"radius_over_r1\":4,\"filling_factor\":0.4}}},"
                    "\"vary\":{\"effects.damping\":[\"none\",{\"model\":\"viscous\",\"ratio\":0.05}],"
                    "\"setup.impact_parameter\":{\"from\":0,\"to\":2e-7,\"count\":3}},"
                    "\"report\":{\"group_by\":\"effects.damping\",\"x\":\"setup.impact_parameter\"}}";
    proto_campaign *c = parse_ok(t);
    CHECK(c != NULL && c->n_points == 6);
    if (c != NULL) {
        CHECK(strcmp(proto_campaign_value(c, 3, 0), "{\"model\":\"viscous\",\"ratio\":0.050000000000000003}") == 0);
        CHECK(isnan(proto_campaign_number(c, 3, 0)) && proto_campaign_number(c, 4, 1) == 1e-7);
        CHECK(strcmp(c->runs[4].scene.effects.name[DUST_KIND_DAMPING], "viscous") == 0);
        CHECK(c->runs[4].scene.effects.damping_ratio == 0.05 && c->runs[4].scene.collision.impact_parameter == 1e-7);
        CHECK(c->runs[5].scene.collision.impact_parameter == 2e-7);
    }
    proto_campaign_destroy(&c);
}

/* ------------------------------------------------------------- refusals */

#define BASE "\"scene\":{\"setup\":{\"kind\":\"collision\",\"aggregate\":{\"filling_factor\":0.4}}}"

TEST(bad_files_are_refused)
{
    char big[1024];
    refused("[1,2]", "campaign must be a JSON object", NULL);
    refused("{\"name\":\"x\"", "campaign is not valid JSON", NULL);
    refused("{\"name\":\"x\"} x", "trailing content", NULL);
    refused("{" BASE ",\"vary\":{}}", "campaign.name is required", NULL);
    refused("{\"name\":\"a b\"," BASE ",\"vary\":{}}", "campaign.name", "may hold only");
    refused("{\"name\":\"-a\"," BASE ",\"vary\":{}}", "campaign.name must start", NULL);
    refused("{\"name\":\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\"," BASE ",\"vary\":{}}", "campaign.name must be 1 to 40",
            NULL);
    refused("{\"name\":\"x\",\"name\":\"y\"," BASE ",\"vary\":{}}", "campaign: duplicate key 'name'", NULL);
    refused("{\"name\":\"x\",\"colour\":1," BASE ",\"vary\":{}}", "campaign: unknown key 'colour'", NULL);
    refused("{\"name\":\"x\"," BASE "}", "campaign.vary is required", NULL);
    refused("{\"name\":\"x\",\"vary\":{\"runs\":2}}", "campaign.scene is required", NULL);
    refused("{\"name\":\"x\",\"base_seed\":1.5," BASE ",\"vary\":{}}", "campaign.base_seed must be an integer", NULL);
    /* unknown path: named, with what exists there */
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.aggregate.radius\":[1]}}",
            "campaign.vary: 'setup.aggregate.radius' is not a scene key", "radius_over_r1");
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"colour\":[1]}}", "'colour' is not a scene key", "at the top level");
    /* empty list */
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.aggregate.radius_over_r1\":[]}}",
            "campaign.vary.setup.aggregate.radius_over_r1 is an empty list", NULL);
    /* a point that makes an invalid scene: out of range, and refused physics */
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.aggregate.radius_over_r1\":[5,300],"
            "\"setup.relative_velocity\":[10]}}",
            "campaign point 1 (setup.aggregate.radius_over_r1 = 300", "scene.setup.aggregate.radius_over_r1 must be in");
    refused("{\"name\":\"x\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"relative_velocity\":5,\"aggregate\":"
            "{\"radius_over_r1\":4,\"filling_factor\":0.4}}},\"vary\":{\"time_step\":[0.05,0.9]}}",
            "campaign point 1 (time_step = 0.90000000000000002): the scene is refused", "stability");
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.aggregate.radius_over_r1\":[5]}}",
            "campaign point 0", "scene.setup.relative_velocity is required");
    /* 10^6 points, refused before anything is expanded */
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.aggregate.radius_over_r1\":{\"from\":1,\"to\":100,\"count\":1000},"
            "\"setup.relative_velocity\":{\"from\":1,\"to\":100,\"count\":1000}}}",
            "campaign.vary: 1000000 points x 1 runs = 1000000 runs, more than the limit of 10000", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":[1,2],\"runs\":5001}}",
            "campaign.vary.runs must be an integer in [1, 1000]", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":{\"from\":1,\"to\":2,\"count\":100},"
            "\"runs\":101}}",
            "100 points x 101 runs = 10100 runs", NULL);
    /* duplicates */
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":[1],\"setup.relative_velocity\":[2]}}",
            "campaign.vary: duplicate key 'setup.relative_velocity'", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":[1,2,1.0]}}",
            "campaign.vary.setup.relative_velocity: value 1 appears twice (entries 0 and 2)", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"runs\":2,\"runs\":3}}", "duplicate key 'runs'", NULL);
    /* the scene may not set what varies, nor the seed */
    refused("{\"name\":\"x\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"relative_velocity\":5,\"aggregate\":"
            "{\"radius_over_r1\":4,\"filling_factor\":0.4}}},\"vary\":{\"setup.relative_velocity\":[1,2]}}",
            "campaign.scene.setup.relative_velocity is varied", NULL);
    refused("{\"name\":\"x\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"seed\":3,\"relative_velocity\":5,"
            "\"aggregate\":{\"radius_over_r1\":4,\"filling_factor\":0.4}}},\"vary\":{\"runs\":2}}",
            "campaign.scene.setup.seed", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.seed\":[1,2]}}", "'setup.seed' cannot vary", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.aggregate\":[1]}}", "'setup.aggregate' is an object", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"checkpoint.keep\":[1,2]}}", "'checkpoint.keep' is a run option", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"material\":[\"ice\"],\"material.radius\":[1e-7]}}", "overlap", NULL);
    /* generators */
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"effects.sliding\":{\"from\":1,\"to\":2,\"count\":2}}}",
            "campaign.vary.effects.sliding: a range generator needs a numeric key", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":{\"from\":1,\"count\":2}}}",
            "campaign.vary.setup.relative_velocity.to is required", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":{\"from\":1,\"to\":2,\"count\":0}}}",
            "campaign.vary.setup.relative_velocity.count must be an integer in [1, 10000], got 0", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":{\"from\":1,\"log10_to\":2,\"count\":2}}}",
            "must be {\"from\", \"to\", \"count\"} or", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":{\"from\":1,\"to\":2,\"count\":2,\"step\":1}}}",
            "unknown key 'step'", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":5}}",
            "campaign.vary.setup.relative_velocity must be a list of values or a range", NULL);
    /* runs of a pair scene would be identical */
    refused("{\"name\":\"x\",\"scene\":{\"setup\":{\"kind\":\"pair\"}},\"vary\":{\"setup.relative_velocity\":[8],"
            "\"runs\":2}}",
            "campaign.vary.runs must be 1 for pair scenes", NULL);
    /* an unknown kind: the scene's rule names it (the fuzzer's find: the kind was read after its free) */
    refused("{\"name\":\"x\",\"scene\":{\"setup\":{\"kind\":\"colyision\",\"aggregate\":{\"filling_factor\":0.4}}},"
            "\"vary\":{\"setup.aggregate.radius_over_r1\":[5],\"setup.relative_velocity\":[40],\"runs\":2}}",
            "campaign point 0", "scene.setup.kind must be one of");
    /* report keys */
    refused(study_with(big, sizeof big, "[10]", "\"report\":{\"group_by\":\"time_step\"},"),
            "campaign.report.group_by: 'time_step' is not a key of campaign.vary", NULL);
    refused(study_with(big, sizeof big, "[10]", "\"report\":{\"y\":1},"), "campaign.report: unknown key 'y'", NULL);
    /* a value that does not fit where it goes */
    refused("{\"name\":\"x\",\"scene\":{\"material\":\"ice\",\"setup\":{\"kind\":\"pair\",\"relative_velocity\":8}},"
            "\"vary\":{\"material.radius\":[1e-7]}}",
            "campaign.scene.material is a string", NULL);
    refused("{\"name\":\"x\"," BASE ",\"vary\":{\"setup.relative_velocity\":[\"fast\"],"
            "\"setup.aggregate.radius_over_r1\":[4]}}",
            "scene.setup.relative_velocity must be a number", NULL);
}

int main(void)
{
    RUN(size_study_expands);
    RUN(mini_study_expands);
    RUN(seeds_follow_the_point);
    RUN(canonical_text);
    RUN(lists_of_any_value);
    RUN(bad_files_are_refused);
    return test_summary();
}
