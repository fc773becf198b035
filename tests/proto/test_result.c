/*
 * test_result.c -- the result.json encoder (proto/result.c).
 *
 * What it proves, on hand-filled dust_result records (no simulation):
 *   - every documented key is present, for a collision and for a pair, and
 *     the pair-only / collision-only keys appear only there;
 *   - doubles are written exactly (re-read bit for bit), integers as JSON
 *     integers, non-finite values as null (never NaN/Inf text);
 *   - energy.drift is final.total - initial.total, and the stored scene is
 *     itself a valid scene equal to the one given;
 *   - two encodings of the same record differ only in wall_seconds.
 *
 * Layout: a filled-in record, key checks, exactness checks, main.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "result.h"
#include "scene.h"
#include "testlib.h"

static size_t frag_sizes[] = {700, 90, 7, 1, 1, 1};

static void fill(dust_result *r, dust_scene *sc, dust_setup_kind kind)
{
    memset(r, 0, sizeof *r);
    char err[256];
    const char *json = kind == DUST_SETUP_PAIR
                           ? "{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}}"
                           : "{\"effects\": {\"damping\": {\"model\": \"viscoelastic\", \"t_vis\": 1e-12}},"
                             " \"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"seed\": 7,"
                             " \"aggregate\": {\"radius_over_r1\": 10, \"filling_factor\": 0.4}}}";
    if (proto_scene_parse(json, strlen(json), sc, err, sizeof err) != DUST_OK)
        fprintf(stderr, "scene: %s\n", err);
    if (dust_scene_resolve(sc, err, sizeof err) != DUST_OK)
        fprintf(stderr, "resolve: %s\n", err);
    r->n_total = 800;
    r->n_target = 400;
    r->n_projectile = 400;
    r->n_largest = 700;
    r->f_gro = (700.0 - 400.0) / 400.0;
    r->outcome = DUST_OUTCOME_STICKING;
    r->n_fragments = sizeof frag_sizes / sizeof frag_sizes[0];
    r->fragments = frag_sizes;
    r->n_monomers = 3;
    r->largest[0].size = 700;
    r->largest[0].com_velocity[0] = 0.1 + 0.2;
    r->largest[1].size = 90;
    r->largest[1].com_velocity[1] = -1.0000000000000002;
    r->steps = 4503599627370497; /* > 2^52: cJSON's own printer would round it */
    r->time = 1e-5 / 3.0;
    r->dt = 5.4723483304152252e-12;
    r->t_c = 2.7361741652076126e-10;
    r->stopped_because = DUST_STOP_DECIDED;
    r->coordination_initial = 6.04;
    r->aggregates[0].n = 400;
    r->aggregates[0].histogram[6] = 123;
    r->aggregates[0].components = 1;
    r->aggregates[1].n = 400;
    r->energy_initial.kin_trans = 4.1887902047863905e-15;
    r->energy_initial.total = 3.9e-15;
    r->energy_final.total = 3.9e-15 + 1e-20;
    r->energy_final.damping = 1e-16;
    r->counters.created = 12345;
    r->counters.nlist_builds = 99;
    r->relative_velocity_after = 5.3198188057220577;
    r->restitution = kind == DUST_SETUP_PAIR ? 0.66497735071525721 : NAN;
    r->stuck = false;
}

static cJSON *encode(const dust_result *r, const dust_scene *sc, double wall)
{
    char *text = proto_result_to_json(r, sc, wall);
    if (text == NULL)
        return NULL;
    cJSON *j = cJSON_Parse(text);
    if (strstr(text, "nan") || strstr(text, "inf")) {
        fprintf(stderr, "non-finite text in result\n");
        cJSON_Delete(j);
        j = NULL;
    }
    free(text);
    return j;
}

static const char *common_keys[] = {
    "version", "units", "n_total", "n_target", "n_projectile", "n_largest", "f_gro", "outcome", "fragments",
    "n_fragments", "n_monomers", "largest", "steps", "time", "dt", "t_c", "wall_seconds", "stopped_because", "engine",
    "coordination_initial", "energy", "counters", "effects", "scene"};
static const char *energy_keys[] = {"kinetic_translational", "kinetic_rotational", "u_normal", "u_sliding",
                                    "u_rolling", "u_twisting", "formed", "broken", "inelastic_sliding",
                                    "inelastic_rolling", "inelastic_twisting", "damping", "total"};
static const char *counter_keys[] = {"contacts", "created", "deleted", "inelastic_sliding", "inelastic_rolling",
                                     "inelastic_twisting", "neighbour_builds"};
static const char *pair_keys[] = {"relative_velocity_after", "restitution", "stuck"};

static int has(const cJSON *o, const char *k)
{
    int ok = cJSON_GetObjectItemCaseSensitive(o, k) != NULL;
    if (!ok)
        fprintf(stderr, "missing key %s\n", k);
    return ok;
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

TEST(collision_keys_and_values)
{
    dust_result r;
    dust_scene sc;
    fill(&r, &sc, DUST_SETUP_COLLISION);
    cJSON *j = encode(&r, &sc, 1.5);
    CHECK(j != NULL);
    if (j == NULL)
        return;
    for (size_t i = 0; i < sizeof common_keys / sizeof common_keys[0]; i++)
        CHECK(has(j, common_keys[i]));
    CHECK(has(j, "aggregates"));
    for (size_t i = 0; i < sizeof pair_keys / sizeof pair_keys[0]; i++)
        CHECK(cJSON_GetObjectItemCaseSensitive(j, pair_keys[i]) == NULL);
    const cJSON *en = cJSON_GetObjectItemCaseSensitive(j, "energy");
    for (int part = 0; part < 2; part++) {
        const cJSON *e = cJSON_GetObjectItemCaseSensitive(en, part ? "final" : "initial");
        for (size_t i = 0; i < sizeof energy_keys / sizeof energy_keys[0]; i++)
            CHECK(has(e, energy_keys[i]));
    }
    CHECK(same_bits(cJSON_GetObjectItemCaseSensitive(en, "drift")->valuedouble,
                    r.energy_final.total - r.energy_initial.total));
    const cJSON *cn = cJSON_GetObjectItemCaseSensitive(j, "counters");
    for (size_t i = 0; i < sizeof counter_keys / sizeof counter_keys[0]; i++)
        CHECK(has(cn, counter_keys[i]));
    CHECK(cJSON_GetObjectItemCaseSensitive(cn, "neighbour_builds")->valuedouble == 99.0);

    const cJSON *aggs = cJSON_GetObjectItemCaseSensitive(j, "aggregates");
    CHECK(cJSON_GetArraySize(aggs) == 2);
    const cJSON *a0 = cJSON_GetArrayItem(aggs, 0);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(a0, "histogram")) == 13);
    CHECK(cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(a0, "histogram"), 6)->valuedouble == 123.0);
    CHECK(has(a0, "coordination_interior") && has(a0, "components") && has(a0, "sites") && has(a0, "contacts"));
    CHECK(has(a0, "profile_radius") && cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(a0, "profile")) == 5 &&
          cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(a0, "profile_filling_factor")) == 5);

    /* Exact doubles, exact strings, arrays. */
    const cJSON *lg = cJSON_GetObjectItemCaseSensitive(j, "largest");
    CHECK(cJSON_GetArraySize(lg) == 2); /* entries of size 0 are left out */
    const cJSON *v0 = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(lg, 0), "com_velocity");
    CHECK(same_bits(cJSON_GetArrayItem(v0, 0)->valuedouble, 0.1 + 0.2));
    const cJSON *v1 = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(lg, 1), "com_velocity");
    CHECK(same_bits(cJSON_GetArrayItem(v1, 1)->valuedouble, -1.0000000000000002));
    CHECK(same_bits(cJSON_GetObjectItemCaseSensitive(j, "time")->valuedouble, 1e-5 / 3.0));
    CHECK(same_bits(cJSON_GetObjectItemCaseSensitive(j, "f_gro")->valuedouble, 0.75));
    CHECK(cJSON_GetObjectItemCaseSensitive(j, "steps")->valuedouble == 4503599627370497.0);
    CHECK(strcmp(cJSON_GetObjectItemCaseSensitive(j, "outcome")->valuestring, "sticking") == 0);
    CHECK(strcmp(cJSON_GetObjectItemCaseSensitive(j, "version")->valuestring, DUST_VERSION) == 0);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(j, "fragments")) == 6);

    /* Effects with the coefficient that ran. */
    const cJSON *ef = cJSON_GetObjectItemCaseSensitive(j, "effects");
    CHECK(strcmp(cJSON_GetObjectItemCaseSensitive(ef, "damping")->valuestring, "viscoelastic") == 0);
    CHECK(same_bits(cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(ef, "coefficients"), "t_vis")
                        ->valuedouble,
                    1e-12));

    /* The stored scene decodes back to the scene given. */
    char *st = cJSON_PrintUnformatted(cJSON_GetObjectItemCaseSensitive(j, "scene"));
    dust_scene back;
    char err[256];
    CHECK(st != NULL && proto_scene_parse(st, strlen(st), &back, err, sizeof err) == DUST_OK);
    CHECK(same_bits(back.collision.gap, sc.collision.gap) && same_bits(back.stop.max_time, sc.stop.max_time) &&
          back.collision.seed == 7 && same_bits(back.time_step, sc.time_step));
    cJSON_free(st);
    cJSON_Delete(j);
}

TEST(pair_keys_and_null_for_non_finite)
{
    dust_result r;
    dust_scene sc;
    fill(&r, &sc, DUST_SETUP_PAIR);
    r.f_gro = NAN;
    r.restitution = INFINITY;
    cJSON *j = encode(&r, &sc, 0.25);
    CHECK(j != NULL);
    if (j == NULL)
        return;
    for (size_t i = 0; i < sizeof pair_keys / sizeof pair_keys[0]; i++)
        CHECK(has(j, pair_keys[i]));
    CHECK(cJSON_GetObjectItemCaseSensitive(j, "aggregates") == NULL);
    CHECK(cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(j, "f_gro")));
    CHECK(cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(j, "restitution")));
    CHECK(cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(j, "stuck")));
    CHECK(same_bits(cJSON_GetObjectItemCaseSensitive(j, "relative_velocity_after")->valuedouble,
                    5.3198188057220577));
    cJSON_Delete(j);
}

TEST(only_wall_seconds_differs)
{
    dust_result r;
    dust_scene sc;
    fill(&r, &sc, DUST_SETUP_COLLISION);
    char *a = proto_result_to_json(&r, &sc, 1.0);
    char *b = proto_result_to_json(&r, &sc, 123.456);
    CHECK(a != NULL && b != NULL);
    if (a == NULL || b == NULL) {
        free(a);
        free(b);
        return;
    }
    CHECK(a[strlen(a) - 1] == '\n');
    /* Compare line by line, skipping the wall_seconds line. */
    const char *pa = a, *pb = b;
    int diff_lines = 0, wall_lines = 0;
    while (*pa && *pb) {
        const char *ea = strchr(pa, '\n'), *eb = strchr(pb, '\n');
        size_t la = ea ? (size_t)(ea - pa) : strlen(pa), lb = eb ? (size_t)(eb - pb) : strlen(pb);
        int is_wall = strstr(pa, "\"wall_seconds\"") != NULL && strstr(pa, "\"wall_seconds\"") < pa + la;
        wall_lines += is_wall;
        if (!is_wall && (la != lb || memcmp(pa, pb, la) != 0))
            diff_lines++;
        pa += la + (ea != NULL);
        pb += lb + (eb != NULL);
    }
    CHECK(*pa == '\0' && *pb == '\0');
    CHECK(wall_lines == 1);
    CHECK(diff_lines == 0);
    free(a);
    free(b);
}

int main(void)
{
    RUN(collision_keys_and_values);
    RUN(pair_keys_and_null_for_non_finite);
    RUN(only_wall_seconds_differs);
    return test_summary();
}
