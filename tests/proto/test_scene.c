/*
 * test_scene.c -- the scene file format (proto/scene.c): round trips and
 * malformed input.
 *
 * What it proves:
 *   - every example scene parses, and parse -> encode -> parse gives the
 *     identical scene, bit for bit, also after dust_scene_resolve and for
 *     doubles that cJSON's own printer would round (0.1 + 0.2, subnormals,
 *     -0.0);
 *   - every class of error (wrong type, out of range, non-finite, missing,
 *     unknown key, duplicate key, a key that does not apply to the chosen
 *     kind or damping model, bad enum or effect name, bad integer) is
 *     refused with DUST_EINVAL and a message that names the full path;
 *   - the output scene is untouched on every error (checked byte for byte);
 *   - garbage, truncated, deeply nested and non-NUL-terminated input is
 *     refused cleanly;
 *   - encoding never writes NaN/Inf, null or cJSON-rounded numbers;
 *   - contact_creation: both names decode to their dust_creation value and
 *     round-trip (also resolved), absence leaves the engine default, and the
 *     resolved scene echoes it by name.
 *
 * Layout: helpers (bitwise scene comparison, parse wrappers), the
 * round-trip tests, the table of error cases, garbage input, main.
 * DUST_EXAMPLES_DIR is set by tests/proto/CMakeLists.txt.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "scene.h"
#include "testlib.h"

#ifndef DUST_EXAMPLES_DIR
#error "DUST_EXAMPLES_DIR must point at the examples/ folder"
#endif

/* ------------------------------------------------------------ helpers */

static int same_double(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static int same_cpe(const dust_aggregate_params *a, const dust_aggregate_params *b)
{
    return same_double(a->radius_over_r1, b->radius_over_r1) && same_double(a->filling_factor, b->filling_factor) &&
           a->spacing == b->spacing && a->cut == b->cut && a->lattice == b->lattice;
}

/* Field-by-field bitwise equality (struct padding is not compared). */
static int scene_same(const dust_scene *a, const dust_scene *b)
{
    const dust_material *ma = &a->material, *mb = &b->material;
    int ok = same_double(ma->radius, mb->radius) && same_double(ma->density, mb->density) &&
             same_double(ma->youngs_modulus, mb->youngs_modulus) &&
             same_double(ma->poisson_ratio, mb->poisson_ratio) &&
             same_double(ma->surface_energy, mb->surface_energy) &&
             same_double(ma->critical_rolling_displacement, mb->critical_rolling_displacement) &&
             strcmp(a->material_name, b->material_name) == 0;
    for (int k = 0; k < DUST_KIND_COUNT; k++)
        ok = ok && strcmp(a->effects.name[k], b->effects.name[k]) == 0;
    ok = ok && same_double(a->effects.damping_ratio, b->effects.damping_ratio) &&
         same_double(a->effects.t_vis, b->effects.t_vis) && a->kind == b->kind;
    ok = ok && same_double(a->pair.relative_velocity, b->pair.relative_velocity) &&
         same_double(a->pair.gap, b->pair.gap) && same_double(a->pair.offset, b->pair.offset);
    for (int d = 0; d < 3; d++)
        ok = ok && same_double(a->pair.spin_i[d], b->pair.spin_i[d]) && same_double(a->pair.spin_j[d], b->pair.spin_j[d]);
    const dust_collision_setup *ca = &a->collision, *cb = &b->collision;
    ok = ok && same_double(ca->relative_velocity, cb->relative_velocity) &&
         same_double(ca->impact_parameter, cb->impact_parameter) && same_double(ca->gap, cb->gap) &&
         ca->seed == cb->seed && same_cpe(&ca->aggregate, &cb->aggregate) &&
         ca->projectile_differs == cb->projectile_differs && same_cpe(&ca->projectile, &cb->projectile);
    ok = ok && same_double(a->time_step, b->time_step) && a->creation == b->creation &&
         same_double(a->stop.max_time, b->stop.max_time) &&
         a->stop.when_decided == b->stop.when_decided &&
         same_double(a->stop.check_interval, b->stop.check_interval) &&
         same_double(a->stop.min_time, b->stop.min_time) && same_double(a->stop.quiet_window, b->stop.quiet_window) &&
         same_double(a->stop.separation_gap, b->stop.separation_gap);
    return ok;
}

static char *read_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return NULL;
    char *buf = malloc(1 << 16);
    size_t n = buf ? fread(buf, 1, (1 << 16) - 1, f) : 0;
    fclose(f);
    if (buf)
        buf[n] = '\0';
    *len = n;
    return buf;
}

static dust_status parse_str(const char *json, dust_scene *out, char *err, size_t errlen)
{
    return proto_scene_parse(json, strlen(json), out, err, errlen);
}

/* Encodes sc, prints it, parses it back into *back; returns the status and
 * leaves the printed text in *text (caller frees with cJSON_free). */
static dust_status reencode(const dust_scene *sc, dust_scene *back, char **text)
{
    char err[512];
    cJSON *j = proto_scene_to_json(sc);
    *text = NULL;
    if (j == NULL)
        return DUST_ENOMEM;
    *text = cJSON_PrintUnformatted(j);
    cJSON_Delete(j);
    if (*text == NULL)
        return DUST_ENOMEM;
    dust_status st = parse_str(*text, back, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "re-parse failed: %s\n  text: %s\n", err, *text);
    return st;
}

static int round_trips(const dust_scene *sc)
{
    dust_scene back;
    char *text;
    dust_status st = reencode(sc, &back, &text);
    int ok = st == DUST_OK && scene_same(sc, &back);
    if (st == DUST_OK && !ok)
        fprintf(stderr, "round trip differs: %s\n", text);
    /* Never NaN/Inf/null, never a cJSON-rounded number. */
    if (text != NULL && (strstr(text, "nan") || strstr(text, "inf") || strstr(text, "null"))) {
        fprintf(stderr, "non-finite value written: %s\n", text);
        ok = 0;
    }
    cJSON_free(text);
    return ok;
}

static const char *examples[] = {"pair_8ms.json", "collision_small.json", "collision_r30_10ms.json",
                                 "collision_damped.json", "collision_compressed.json"};

/* --------------------------------------------------------- round trips */

TEST(examples_parse_and_round_trip)
{
    for (size_t i = 0; i < sizeof examples / sizeof examples[0]; i++) {
        char path[1024], err[512];
        snprintf(path, sizeof path, "%s/%s", DUST_EXAMPLES_DIR, examples[i]);
        size_t len = 0;
        char *text = read_text(path, &len);
        CHECK(text != NULL);
        if (text == NULL)
            continue;
        dust_scene sc;
        dust_status st = proto_scene_parse(text, len, &sc, err, sizeof err);
        if (st != DUST_OK)
            fprintf(stderr, "%s: %s\n", examples[i], err);
        CHECK(st == DUST_OK);
        CHECK(round_trips(&sc));

        /* The resolved scene (every default filled) also round-trips. */
        dust_scene res = sc;
        st = dust_scene_resolve(&res, err, sizeof err);
        if (st != DUST_OK)
            fprintf(stderr, "%s: resolve: %s\n", examples[i], err);
        CHECK(st == DUST_OK);
        CHECK(round_trips(&res));
        free(text);
    }
}

TEST(example_contents)
{
    char path[1024], err[512];
    size_t len;
    dust_scene sc;
    snprintf(path, sizeof path, "%s/collision_r30_10ms.json", DUST_EXAMPLES_DIR);
    char *text = read_text(path, &len);
    CHECK(text != NULL && proto_scene_parse(text, len, &sc, err, sizeof err) == DUST_OK);
    CHECK(sc.kind == DUST_SETUP_COLLISION);
    CHECK(sc.collision.aggregate.radius_over_r1 == 30.0);
    CHECK(sc.collision.relative_velocity == 10.0);
    CHECK(sc.time_step == 0.05);
    CHECK(strcmp(sc.effects.name[DUST_KIND_DAMPING], "none") == 0);
    free(text);

    snprintf(path, sizeof path, "%s/collision_damped.json", DUST_EXAMPLES_DIR);
    text = read_text(path, &len);
    CHECK(text != NULL && proto_scene_parse(text, len, &sc, err, sizeof err) == DUST_OK);
    CHECK(strcmp(sc.effects.name[DUST_KIND_DAMPING], "viscoelastic") == 0);
    CHECK(sc.effects.t_vis == 1e-12);
    free(text);

    snprintf(path, sizeof path, "%s/pair_8ms.json", DUST_EXAMPLES_DIR);
    text = read_text(path, &len);
    CHECK(text != NULL && proto_scene_parse(text, len, &sc, err, sizeof err) == DUST_OK);
    CHECK(sc.kind == DUST_SETUP_PAIR && sc.pair.relative_velocity == 8.0);
    free(text);
}

TEST(defaults_overlay)
{
    char err[512];
    dust_scene sc, def = dust_scene_default();
    CHECK(parse_str("{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}}", &sc, err, sizeof err) ==
          DUST_OK);
    def.pair.relative_velocity = 8.0;
    CHECK(scene_same(&sc, &def)); /* everything else exactly as dust_scene_default() */
    CHECK(isnan(sc.time_step) && isnan(sc.pair.gap) && isnan(sc.stop.max_time));
    CHECK(strcmp(sc.material_name, "ice") == 0);
    CHECK(round_trips(&sc));
}

TEST(awkward_doubles_round_trip)
{
    char err[512];
    dust_scene sc;
    CHECK(parse_str("{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}}", &sc, err, sizeof err) ==
          DUST_OK);
    sc.pair.relative_velocity = 0.1 + 0.2;        /* cJSON prints 0.3 */
    sc.pair.gap = 4.9406564584124654e-324;        /* smallest subnormal */
    sc.pair.offset = -0.0;                        /* sign must survive */
    sc.pair.spin_i[0] = 1.0000000000000002;       /* cJSON prints 1 */
    sc.pair.spin_j[2] = -123456.78901234567;
    sc.time_step = 0.049999999999999996;
    sc.stop.max_time = 1e-5 / 3.0;
    sc.stop.when_decided = false;
    CHECK(round_trips(&sc));

    /* And the same through the collision rows, with a projectile. */
    const char *coll = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"seed\": 9007199254740991,"
                       " \"aggregate\": {\"radius_over_r1\": 10, \"filling_factor\": 0.4},"
                       " \"projectile\": {\"radius_over_r1\": 6, \"filling_factor\": 0.35,"
                       " \"spacing\": \"touching\", \"cut\": \"whole\", \"lattice\": \"hcp\"}}}";
    CHECK(parse_str(coll, &sc, err, sizeof err) == DUST_OK);
    CHECK(sc.collision.aggregate.cut == DUST_CUT_CENTRE); /* the default */
    CHECK(sc.collision.projectile.cut == DUST_CUT_WHOLE);
    CHECK(sc.collision.aggregate.lattice == DUST_LATTICE_FCC); /* the default */
    CHECK(sc.collision.projectile.lattice == DUST_LATTICE_HCP);
    CHECK(sc.collision.seed == 9007199254740991ull);
    CHECK(sc.collision.projectile_differs);
    CHECK(sc.collision.projectile.radius_over_r1 == 6.0);
    CHECK(sc.collision.projectile.spacing == DUST_SPACING_TOUCHING);
    sc.collision.impact_parameter = 1e-7 / 3.0;
    sc.collision.aggregate.filling_factor = 0.1 + 0.2;
    CHECK(round_trips(&sc));
}

TEST(custom_material_and_damping_round_trip)
{
    char err[512];
    dust_scene sc;
    const char *j = "{\"material\": {\"radius\": 6e-7, \"density\": 2650, \"youngs_modulus\": 5.4e10,"
                    " \"poisson_ratio\": 0.17, \"surface_energy\": 0.02, \"critical_rolling_displacement\": 2e-9},"
                    " \"effects\": {\"damping\": {\"model\": \"viscous\", \"ratio\": 0.01}, \"twisting\": \"none\"},"
                    " \"setup\": {\"kind\": \"pair\", \"relative_velocity\": 1.5, \"offset\": 1e-8,"
                    " \"spin_i\": [0, 0, 1e6], \"spin_j\": [-1, 2, -3]}}";
    dust_status st = parse_str(j, &sc, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "%s\n", err);
    CHECK(st == DUST_OK);
    CHECK(strcmp(sc.material_name, "custom") == 0);
    CHECK(sc.material.density == 2650.0);
    CHECK(strcmp(sc.effects.name[DUST_KIND_DAMPING], "viscous") == 0 && sc.effects.damping_ratio == 0.01);
    CHECK(strcmp(sc.effects.name[DUST_KIND_TWISTING], "none") == 0);
    CHECK(sc.pair.spin_i[2] == 1e6 && sc.pair.spin_j[1] == 2.0);
    CHECK(round_trips(&sc));

    /* An object material equal to ice stays "custom" through a round trip. */
    j = "{\"material\": {\"radius\": 1e-7, \"density\": 1000, \"youngs_modulus\": 7e9, \"poisson_ratio\": 0.25,"
        " \"surface_energy\": 0.1, \"critical_rolling_displacement\": 8e-10},"
        " \"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}}";
    CHECK(parse_str(j, &sc, err, sizeof err) == DUST_OK);
    CHECK(strcmp(sc.material_name, "custom") == 0);
    CHECK(round_trips(&sc));
}

/* --------------------------------------------------------- error classes */

typedef struct bad_case {
    const char *json;
    const char *expect; /* substring of the message */
} bad_case;

#define PAIR "\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}"
#define AGG "\"aggregate\": {\"radius_over_r1\": 10, \"filling_factor\": 0.4}"
#define COLL(extra) "\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, " AGG extra "}"

static const bad_case bad_cases[] = {
    /* range */
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius_over_r1\": 10,"
     " \"filling_factor\": 1.2}}}",
     "scene.setup.aggregate.filling_factor must be in (0, 0.74], got 1.2"},
    {"{" COLL(", \"projectile\": {\"radius_over_r1\": 10, \"filling_factor\": 0}") "}",
     "scene.setup.projectile.filling_factor must be in (0, 0.74]"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": -8}}", "scene.setup.relative_velocity must be in (0,"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 0}}", "scene.setup.relative_velocity must be in (0,"},
    {"{" PAIR ", \"time_step\": 0}", "scene.time_step must be in (0, 1] t_c, got 0"},
    {"{" PAIR ", \"time_step\": 2}", "scene.time_step must be in (0, 1]"},
    {"{" PAIR ", \"stop\": {\"max_time\": -1e-6}}", "scene.stop.max_time must be in"},
    {"{" PAIR ", \"material\": {\"radius\": 1e-7, \"density\": 1000, \"youngs_modulus\": 7e9,"
     " \"poisson_ratio\": 0.5, \"surface_energy\": 0.1, \"critical_rolling_displacement\": 8e-10}}",
     "scene.material.poisson_ratio must be in (0, 0.5)"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"model\": \"viscous\", \"ratio\": -0.1}}}",
     "scene.effects.damping.ratio must be in [0, 100]"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, \"spin_i\": [0, 1e13, 0]}}",
     "scene.setup.spin_i[1] must be in"},
    /* non-finite (cJSON reads 1e999 as inf) */
    {"{" PAIR ", \"time_step\": 1e999}", "scene.time_step must be finite"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": -1e999}}", "scene.setup.relative_velocity must be finite"},
    /* types */
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": \"8\"}}",
     "scene.setup.relative_velocity must be a number (m/s), got a string"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": null}}", "scene.setup.relative_velocity must be a number"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": true}}", "scene.setup.relative_velocity must be a number"},
    {"{" PAIR ", \"stop\": {\"when_decided\": 1}}", "scene.stop.when_decided must be true or false, got a number"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, \"spin_i\": [1, 2]}}",
     "scene.setup.spin_i must be an array of 3 numbers"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, \"spin_j\": 3}}",
     "scene.setup.spin_j must be an array of 3 numbers"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, \"spin_i\": [1, \"a\", 3]}}",
     "scene.setup.spin_i[1] must be a number"},
    {"{\"setup\": []}", "scene.setup must be an object, got an array"},
    {"{" PAIR ", \"stop\": 5}", "scene.stop must be an object"},
    {"{" PAIR ", \"effects\": \"jkr\"}", "scene.effects must be an object"},
    {"{" PAIR ", \"material\": 5}", "scene.material must be a preset name or an object"},
    {"{" PAIR ", \"material\": \"rock\"}", "scene.material: unknown material 'rock'"},
    {"{" PAIR ", \"effects\": {\"normal\": 3}}", "scene.effects.normal must be a string"},
    {"{" PAIR ", \"effects\": {\"damping\": 0.1}}", "scene.effects.damping must be \"none\" or an object"},
    /* integers */
    {"{" COLL(", \"seed\": 1.5") "}", "scene.setup.seed must be an integer in [0, 9007199254740991], got 1.5"},
    {"{" COLL(", \"seed\": -1") "}", "scene.setup.seed must be an integer"},
    {"{" COLL(", \"seed\": 9007199254740992") "}", "scene.setup.seed must be an integer"},
    {"{" COLL(", \"seed\": 1e300") "}", "scene.setup.seed must be an integer"},
    {"{" COLL(", \"seed\": \"1\"") "}", "scene.setup.seed must be an integer, got a string"},
    /* choices and effects */
    {"{" PAIR ", \"contact_creation\": \"exact\"}",
     "scene.contact_creation must be one of \"boundary\", \"substep\", got 'exact'"},
    {"{" PAIR ", \"contact_creation\": 1}", "scene.contact_creation must be one of \"boundary\", \"substep\", got a number"},
    {"{" PAIR ", \"contact_creation\": \"Substep\"}", "scene.contact_creation must be one of"},
    {"{" PAIR ", \"contact_creation\": \"substep\", \"contact_creation\": \"boundary\"}",
     "scene: duplicate key 'contact_creation'"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, \"contact_creation\": \"substep\"}}",
     "scene.setup: unknown key 'contact_creation'"},
    {"{\"setup\": {\"kind\": \"triple\", \"relative_velocity\": 8}}",
     "scene.setup.kind must be one of \"pair\", \"collision\", got 'triple'"},
    {"{\"setup\": {\"kind\": 1, \"relative_velocity\": 8}}", "scene.setup.kind must be one of"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius_over_r1\": 10,"
     " \"filling_factor\": 0.4, \"spacing\": \"loose\"}}}",
     "scene.setup.aggregate.spacing must be one of \"equilibrium\", \"touching\", got 'loose'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius_over_r1\": 10,"
     " \"filling_factor\": 0.4, \"cut\": \"edge\"}}}",
     "scene.setup.aggregate.cut must be one of \"centre\", \"whole\", got 'edge'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"method\": \"bpca\","
     " \"n_particles\": 10, \"cut\": \"whole\"}}}",
     "scene.setup.aggregate.cut does not apply to method 'bpca'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius_over_r1\": 10,"
     " \"filling_factor\": 0.4, \"lattice\": \"bcc\"}}}",
     "scene.setup.aggregate.lattice must be one of \"fcc\", \"hcp\", got 'bcc'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius_over_r1\": 10,"
     " \"filling_factor\": 0.4}, \"projectile\": {\"radius_over_r1\": 10, \"filling_factor\": 0.4,"
     " \"lattice\": \"HCP\"}}}",
     "scene.setup.projectile.lattice must be one of \"fcc\", \"hcp\", got 'HCP'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"method\": \"bpca\","
     " \"n_particles\": 10, \"lattice\": \"hcp\"}}}",
     "scene.setup.aggregate.lattice does not apply to method 'bpca'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"method\": \"dla\","
     " \"radius_over_r1\": 10, \"filling_factor\": 0.4}}}",
     "scene.setup.aggregate.method: unknown method 'dla' (known: cpe, bpca, bcca, compressed, file)"},
    {"{" PAIR ", \"effects\": {\"rolling\": \"foo\"}}", "scene.effects.rolling: unknown effect 'foo' (known: "},
    {"{" PAIR ", \"effects\": {\"damping\": \"sticky\"}}", "scene.effects.damping: unknown effect 'sticky'"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"model\": \"sticky\"}}}",
     "scene.effects.damping.model: unknown effect 'sticky'"},
    /* damping coefficients */
    {"{" PAIR ", \"effects\": {\"damping\": \"viscous\"}}", "scene.effects.damping.ratio is required"},
    {"{" PAIR ", \"effects\": {\"damping\": \"viscoelastic\"}}", "scene.effects.damping.t_vis is required"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"model\": \"viscous\"}}}", "scene.effects.damping.ratio is required"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"ratio\": 0.1}}}", "scene.effects.damping.model is required"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"model\": \"viscoelastic\", \"ratio\": 0.1}}}",
     "scene.effects.damping.ratio does not apply to damping model 'viscoelastic'"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"model\": \"none\", \"t_vis\": 1e-12}}}",
     "scene.effects.damping.t_vis does not apply to damping model 'none'"},
    /* required */
    {"{}", "scene.setup is required"},
    {"{\"setup\": {\"relative_velocity\": 8}}", "scene.setup.kind is required"},
    {"{\"setup\": {\"kind\": \"pair\"}}", "scene.setup.relative_velocity is required"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5}}", "scene.setup.aggregate is required"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius_over_r1\": 10}}}",
     "scene.setup.aggregate.filling_factor is required"},
    {"{" COLL(", \"projectile\": {\"filling_factor\": 0.4}") "}",
     "scene.setup.projectile.radius_over_r1 is required"},
    {"{" PAIR ", \"material\": {\"radius\": 1e-7, \"density\": 1000, \"youngs_modulus\": 7e9,"
     " \"poisson_ratio\": 0.25, \"critical_rolling_displacement\": 8e-10}}",
     "scene.material.surface_energy is required"},
    /* unknown keys, keys that do not apply */
    {"{" PAIR ", \"foo\": 1}",
     "scene: unknown key 'foo' (known: material, effects, setup, time_step, contact_creation, engine, stop, checkpoint, snapshots, diagnostics)"},
    {"{" PAIR ", \"effects\": {\"gravity\": \"on\"}}", "scene.effects: unknown key 'gravity'"},
    {"{" PAIR ", \"stop\": {\"max_steps\": 10}}", "scene.stop: unknown key 'max_steps'"},
    {"{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"aggregate\": {\"radius\": 10,"
     " \"filling_factor\": 0.4}}}",
     "scene.setup.aggregate: unknown key 'radius'"},
    {"{" PAIR ", \"material\": {\"radius\": 1e-7, \"density\": 1000, \"youngs_modulus\": 7e9,"
     " \"poisson_ratio\": 0.25, \"surface_energy\": 0.1, \"critical_rolling_displacement\": 8e-10, \"colour\": 1}}",
     "scene.material: unknown key 'colour'"},
    {"{" COLL(", \"spin_i\": [0, 0, 0]") "}", "scene.setup.spin_i does not apply to setup.kind 'collision'"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, " AGG "}}",
     "scene.setup.aggregate does not apply to setup.kind 'pair'"},
    {"{\"setup.kind\": \"pair\", " PAIR "}", "scene: unknown key 'setup.kind'"},
    {"{" PAIR ", \"Time_Step\": 0.02}", "scene: unknown key 'Time_Step'"},
    {"{" PAIR ", \"bad\\u0001key\": 0.02}", "scene: unknown key 'bad?key'"},
    /* duplicates (cJSON would silently use the first) */
    {"{" PAIR ", \"time_step\": 0.02, \"time_step\": 0.05}", "scene: duplicate key 'time_step'"},
    {"{" PAIR ", " PAIR "}", "scene: duplicate key 'setup'"},
    {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8, \"relative_velocity\": 9}}",
     "scene.setup: duplicate key 'relative_velocity'"},
    {"{\"setup\": {\"kind\": \"pair\", \"kind\": \"collision\", \"relative_velocity\": 8}}",
     "scene.setup: duplicate key 'kind'"},
    {"{" PAIR ", \"effects\": {\"rolling\": \"none\", \"rolling\": \"wada\"}}", "scene.effects: duplicate key 'rolling'"},
    {"{" PAIR ", \"effects\": {\"damping\": {\"model\": \"viscous\", \"ratio\": 0.1, \"ratio\": 0.2}}}",
     "scene.effects.damping: duplicate key 'ratio'"},
};

TEST(every_error_names_its_field_and_leaves_output_alone)
{
    for (size_t i = 0; i < sizeof bad_cases / sizeof bad_cases[0]; i++) {
        const bad_case *b = &bad_cases[i];
        dust_scene sc, before;
        memset(&sc, 0xA5, sizeof sc);
        memcpy(&before, &sc, sizeof sc);
        char err[512] = "";
        dust_status st = parse_str(b->json, &sc, err, sizeof err);
        int ok = st == DUST_EINVAL && strstr(err, b->expect) != NULL && strncmp(err, "scene", 5) == 0 &&
                 memcmp(&sc, &before, sizeof sc) == 0;
        if (!ok)
            fprintf(stderr, "case %zu: %s\n  status %d, message: %s\n  expected: %s\n", i, b->json, (int)st, err,
                    b->expect);
        CHECK(ok);
    }
}

TEST(unknown_effect_lists_registered_names)
{
    char err[512], expect[256];
    dust_scene sc;
    CHECK(parse_str("{" PAIR ", \"effects\": {\"rolling\": \"foo\"}}", &sc, err, sizeof err) == DUST_EINVAL);
    size_t n = (size_t)snprintf(expect, sizeof expect, "scene.effects.rolling: unknown effect 'foo' (known: ");
    for (int i = 0; dust_effect_registered(DUST_KIND_ROLLING, i) != NULL; i++)
        n += (size_t)snprintf(expect + n, sizeof expect - n, "%s%s", i ? ", " : "",
                              dust_effect_registered(DUST_KIND_ROLLING, i));
    snprintf(expect + n, sizeof expect - n, ")");
    CHECK(strcmp(err, expect) == 0);
}

TEST(null_error_buffer_is_allowed)
{
    dust_scene sc;
    CHECK(parse_str("{\"foo\": 1}", &sc, NULL, 0) == DUST_EINVAL);
    char tiny[8];
    CHECK(parse_str("{\"foo\": 1}", &sc, tiny, sizeof tiny) == DUST_EINVAL);
    CHECK(strlen(tiny) == sizeof tiny - 1);
}

/* --------------------------------------------------------- garbage */

TEST(garbage_and_truncated_input)
{
    static const char *garbage[] = {
        "",      " ",     "{",      "}",   "[1, 2]", "null",  "42", "\"scene\"", "{\"setup\":", "{\"setup\": {",
        "{} x",  "{}{}",  "\xff\xfe{}", "{'setup': 1}", "{\"setup\": {\"kind\": \"pair\",}}", "{\"a\" 1}",
        "{\"setup\": NaN}", "{\"time_step\": .5}", "{\"time_step\": 0x10}",
    };
    for (size_t i = 0; i < sizeof garbage / sizeof garbage[0]; i++) {
        dust_scene sc, before;
        memset(&sc, 0x5A, sizeof sc);
        memcpy(&before, &sc, sizeof sc);
        char err[512] = "";
        dust_status st = parse_str(garbage[i], &sc, err, sizeof err);
        int ok = st == DUST_EINVAL && strncmp(err, "scene", 5) == 0 && memcmp(&sc, &before, sizeof sc) == 0;
        if (!ok)
            fprintf(stderr, "garbage %zu '%s': status %d, message: %s\n", i, garbage[i], (int)st, err);
        CHECK(ok);
    }
    /* Embedded NUL: the length counts, so what follows the NUL is trailing content. */
    const char with_nul[] = "{" PAIR "}\0{}";
    dust_scene sc;
    char err[512];
    CHECK(proto_scene_parse(with_nul, sizeof with_nul - 1, &sc, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "trailing") != NULL);
    /* Trailing whitespace is fine. */
    CHECK(parse_str("{" PAIR "}\n\t \r\n", &sc, err, sizeof err) == DUST_OK);
    /* NULL / oversized input. */
    CHECK(proto_scene_parse(NULL, 0, &sc, err, sizeof err) == DUST_EINVAL);
    CHECK(proto_scene_parse("{}", (size_t)PROTO_SCENE_MAX_BYTES + 1, &sc, err, sizeof err) == DUST_EINVAL);
}

TEST(input_need_not_be_nul_terminated)
{
    const char *text = "{" PAIR ", \"time_step\": 0.025}";
    size_t len = strlen(text);
    char *buf = malloc(len); /* exactly len bytes, no NUL: ASan catches over-reads */
    CHECK(buf != NULL);
    if (buf == NULL)
        return;
    memcpy(buf, text, len);
    dust_scene sc;
    char err[512];
    CHECK(proto_scene_parse(buf, len, &sc, err, sizeof err) == DUST_OK);
    CHECK(sc.time_step == 0.025);
    /* A truncated copy of the same bytes. */
    CHECK(proto_scene_parse(buf, len - 1, &sc, err, sizeof err) == DUST_EINVAL);
    free(buf);
}

static char *nested(const char *key, int depth)
{
    size_t cap = (size_t)depth * 2 + 64;
    char *s = malloc(cap);
    if (s == NULL)
        return NULL;
    size_t n = (size_t)snprintf(s, cap, "{" PAIR ", \"%s\": ", key);
    for (int i = 0; i < depth; i++)
        s[n++] = '[';
    for (int i = 0; i < depth; i++)
        s[n++] = ']';
    s[n++] = '}';
    s[n] = '\0';
    return s;
}

TEST(deep_nesting)
{
    dust_scene sc;
    char err[512];
    /* Beyond cJSON's nesting limit (1000): refused as invalid JSON. */
    char *s = nested("stop", 5000);
    CHECK(s != NULL && parse_str(s, &sc, err, sizeof err) == DUST_EINVAL);
    free(s);
    /* Within the limit, under an unknown key / a key of the wrong type. */
    s = nested("deep", 900);
    CHECK(s != NULL && parse_str(s, &sc, err, sizeof err) == DUST_EINVAL && strstr(err, "unknown key 'deep'"));
    free(s);
    s = nested("stop", 900);
    CHECK(s != NULL && parse_str(s, &sc, err, sizeof err) == DUST_EINVAL && strstr(err, "scene.stop must be an object"));
    free(s);
}

TEST(many_keys_and_long_strings)
{
    /* 20000 members with distinct unknown names: refused at the first, fast. */
    size_t cap = 20000 * 16 + 64, n = 0;
    char *s = malloc(cap);
    CHECK(s != NULL);
    if (s == NULL)
        return;
    n += (size_t)snprintf(s + n, cap - n, "{" PAIR);
    for (int i = 0; i < 20000; i++)
        n += (size_t)snprintf(s + n, cap - n, ",\"k%d\":%d", i, i);
    snprintf(s + n, cap - n, "}");
    dust_scene sc;
    char err[512];
    CHECK(parse_str(s, &sc, err, sizeof err) == DUST_EINVAL && strstr(err, "unknown key 'k0'"));
    /* A 10000-character effect name is quoted shortened. */
    n = (size_t)snprintf(s, cap, "{" PAIR ", \"effects\": {\"rolling\": \"");
    for (int i = 0; i < 10000; i++)
        s[n++] = 'x';
    snprintf(s + n, cap - n, "\"}}");
    CHECK(parse_str(s, &sc, err, sizeof err) == DUST_EINVAL && strstr(err, "...") && strlen(err) < 200);
    free(s);
}

TEST(contact_creation_round_trip)
{
    char err[512];
    dust_scene sc, def = dust_scene_default();
    static const char *names[] = {"boundary", "substep"};
    static const dust_creation values[] = {DUST_CREATION_BOUNDARY, DUST_CREATION_SUBSTEP};
    for (int k = 0; k < 2; k++) {
        char json[256];
        snprintf(json, sizeof json, "{" PAIR ", \"contact_creation\": \"%s\"}", names[k]);
        dust_status st = parse_str(json, &sc, err, sizeof err);
        if (st != DUST_OK)
            fprintf(stderr, "%s: %s\n", json, err);
        CHECK(st == DUST_OK);
        CHECK(sc.creation == values[k]);
        CHECK(round_trips(&sc));
        /* the encoding names the scheme */
        cJSON *j = proto_scene_to_json(&sc);
        const cJSON *c = cJSON_GetObjectItemCaseSensitive(j, "contact_creation");
        CHECK(cJSON_IsString(c) && strcmp(c->valuestring, names[k]) == 0);
        cJSON_Delete(j);
        /* resolving keeps the choice and the resolved scene echoes it */
        dust_scene res = sc;
        CHECK(dust_scene_resolve(&res, err, sizeof err) == DUST_OK);
        CHECK(res.creation == values[k]);
        CHECK(round_trips(&res));
        /* the same key in a collision scene */
        snprintf(json, sizeof json, "{" COLL("") ", \"contact_creation\": \"%s\"}", names[k]);
        CHECK(parse_str(json, &sc, err, sizeof err) == DUST_OK && sc.creation == values[k]);
        CHECK(round_trips(&sc));
    }
    /* absent: the engine's default, and the encoding still names it */
    CHECK(parse_str("{" PAIR "}", &sc, err, sizeof err) == DUST_OK);
    CHECK(sc.creation == def.creation);
    cJSON *j = proto_scene_to_json(&sc);
    const cJSON *c = cJSON_GetObjectItemCaseSensitive(j, "contact_creation");
    CHECK(cJSON_IsString(c) && strcmp(c->valuestring, def.creation == DUST_CREATION_SUBSTEP ? "substep"
                                                                                          : "boundary") == 0);
    cJSON_Delete(j);
}

TEST(describe_lists_every_path)
{
    size_t need = proto_scene_describe(NULL, 0);
    CHECK(need > 0);
    char *buf = malloc(need + 1);
    CHECK(buf != NULL);
    if (buf == NULL)
        return;
    CHECK(proto_scene_describe(buf, need + 1) == need);
    CHECK(strlen(buf) == need);
    CHECK(strstr(buf, "setup.aggregate.filling_factor") != NULL);
    CHECK(strstr(buf, "effects.damping.t_vis") != NULL);
    CHECK(strstr(buf, "stop.separation_gap") != NULL);
    CHECK(strstr(buf, "contact_creation") != NULL && strstr(buf, "\"boundary\", \"substep\"") != NULL);
    free(buf);
}

int main(void)
{
    RUN(examples_parse_and_round_trip);
    RUN(example_contents);
    RUN(defaults_overlay);
    RUN(awkward_doubles_round_trip);
    RUN(custom_material_and_damping_round_trip);
    RUN(every_error_names_its_field_and_leaves_output_alone);
    RUN(unknown_effect_lists_registered_names);
    RUN(null_error_buffer_is_allowed);
    RUN(garbage_and_truncated_input);
    RUN(input_need_not_be_nul_terminated);
    RUN(deep_nesting);
    RUN(many_keys_and_long_strings);
    RUN(contact_creation_round_trip);
    RUN(describe_lists_every_path);
    return test_summary();
}
