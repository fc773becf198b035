/*
 * scene.c -- decode, validate and encode scene files (format: scene.h).
 *
 * Everything about a scene key lives in one place, the field table `fields`
 * below: its full path, JSON type, the condition under which it exists
 * (e.g. "setup.aggregate" only for kind "collision"), whether it is
 * required, its unit and range, where it is stored in dust_scene, and the
 * default that applies when it is absent.  The decoder, the encoder and the
 * help text are three walks over that table; none of them knows a key name.
 *
 * Decoding (walk_object) visits every member of every JSON object:
 *   1. "selector" fields (setup.kind, effects.damping.model) are applied
 *      first, because the conditions of their siblings depend on them;
 *   2. each member is looked up by (parent path, key) among the rows whose
 *      condition holds.  A key with no row is unknown; a key whose row does
 *      not apply under the current selector is refused as such; a second
 *      member with the same key is a duplicate (cJSON keeps duplicates and
 *      its look-up returns the first, so they must be caught here);
 *   3. every required row of the object that was not seen is reported.
 * Values are written into a working copy of the scene, which is copied to
 * the caller only when everything passed, so on error *out is unchanged.
 *
 * Encoding (emit_object) walks the same rows under the same conditions and
 * writes every field that is set (NaN = unset optional numbers are left
 * out).  Doubles are written with 17 significant digits (json.h), so a
 * decode of the encoding is bitwise the same scene.
 *
 * Run options ("checkpoint", "snapshots", "diagnostics"; rows flagged F_RUN) are decoded
 * the same way but stored in a proto_run_options working copy; the encoder
 * skips them, since they are not part of the scene.
 *
 * Polymorphic keys: "material" is the string "ice" or an object of the
 * material.* rows; "effects.damping" is a string naming a model that takes
 * no coefficient, or an object with "model" and the coefficient rows of that
 * model.  A string naming a model that needs a coefficient is refused with
 * the path of the missing coefficient.
 */
#include "scene.h"

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "json.h"

/* ------------------------------------------------------------ the table */

typedef enum field_type {
    FT_OBJECT,   /* a JSON object whose members are further rows */
    FT_NUMBER,   /* a finite double within [min, max] (ends open by flags) */
    FT_INTEGER,  /* an integral number within [min, max], max < 2^53; uint64_t */
    FT_BOOL,     /* true / false */
    FT_VEC3,     /* an array of exactly 3 numbers, each within [min, max] */
    FT_CHOICE,   /* a string from the row's choice list */
    FT_EFFECT,   /* a string naming a registered effect of the row's kind */
    FT_MATERIAL, /* a preset name or an object of the <row>.* material rows */
    FT_DAMPING,  /* a coefficient-free damping name, or an object */
    FT_METHOD,   /* a string naming a registered aggregate method */
    FT_STRING    /* a string of at most max bytes (no control characters) */
} field_type;

/* When a row exists, as a function of the selectors decoded so far. */
typedef enum field_when {
    W_ALWAYS,
    W_PAIR,        /* setup.kind == "pair" */
    W_COLLISION,   /* setup.kind == "collision" */
    W_VISCOUS,     /* effects.damping model == "viscous" */
    W_VISCOELASTIC, /* effects.damping model == "viscoelastic" */
    /* rows of an aggregate (setup.aggregate.*, setup.projectile.*), kind
     * "collision", by that aggregate's method: */
    W_AGG_CPE,       /* "cpe" */
    W_AGG_BALLISTIC, /* "bpca" or "bcca" */
    W_AGG_BUILT,     /* "cpe", "bpca" or "bcca" */
    W_AGG_FILE,      /* "file" */
    W_AGG_COMPRESSED /* "compressed" (also its "from" object's rows) */
} field_when;

enum {
    F_REQUIRED = 1 << 0,   /* must be present when its parent is present and `when` holds */
    F_SELECTOR = 1 << 1,   /* decoded before its siblings (they depend on it) */
    F_LO_OPEN = 1 << 2,    /* range excludes min */
    F_HI_OPEN = 1 << 3,    /* range excludes max */
    F_PROJECTILE = 1 << 4, /* presence sets collision.projectile_differs */
    F_RUN = 1 << 5,        /* a run option: stored in proto_run_options, never encoded */
    F_JOB_ID = 1 << 6,     /* FT_STRING: a job id, [A-Za-z0-9_-] only */
    F_SPARSE = 1 << 7      /* FT_BOOL: encoded only when true (a key added later: scenes without it
                              encode, and hash, as before) */
};

/* Choice lists (FT_CHOICE).  `store` says which typed member receives the
 * value, so that no enum is written through an int pointer. */
typedef enum choice_store {
    CS_SETUP_KIND,
    CS_SPACING,
    CS_CREATION,
    CS_SELECT,
    CS_ENGINE,
    CS_CUT,
    CS_LATTICE,
    CS_EVENTS
} choice_store;

typedef struct choice_list {
    choice_store store;
    int n;
    const char *names[4];
    int values[4];
} choice_list;

static const choice_list choice_kind = {CS_SETUP_KIND, 2, {"pair", "collision"},
                                        {DUST_SETUP_PAIR, DUST_SETUP_COLLISION}};
static const choice_list choice_spacing = {CS_SPACING, 2, {"equilibrium", "touching"},
                                           {DUST_SPACING_EQUILIBRIUM, DUST_SPACING_TOUCHING}};
static const choice_list choice_cut = {CS_CUT, 2, {"centre", "whole"}, {DUST_CUT_CENTRE, DUST_CUT_WHOLE}};
static const choice_list choice_lattice = {CS_LATTICE, 2, {"fcc", "hcp"}, {DUST_LATTICE_FCC, DUST_LATTICE_HCP}};
static const choice_list choice_events = {CS_EVENTS, 2, {"all", "outcome"}, {DUST_EVENTS_ALL, DUST_EVENTS_OUTCOME}};
static const choice_list choice_select = {CS_SELECT, 2, {"all", "largest"},
                                          {DUST_SELECT_ALL, DUST_SELECT_LARGEST}};
static const choice_list choice_creation = {CS_CREATION, 2, {"boundary", "substep"},
                                            {DUST_CREATION_BOUNDARY, DUST_CREATION_SUBSTEP}};
static const choice_list choice_engine = {CS_ENGINE, 3, {"cpu", "cuda", "gpu-host"},
                                          {DUST_ENGINE_CPU, DUST_ENGINE_CUDA, DUST_ENGINE_GPU_HOST}};

typedef struct field {
    const char *path;          /* full path below "scene", e.g. "setup.aggregate.filling_factor" */
    field_type type;
    field_when when;
    unsigned flags;
    const char *unit;          /* SI unit; "" for dimensionless numbers and non-numbers */
    double min, max;           /* range of FT_NUMBER / FT_INTEGER / FT_VEC3 */
    size_t offset;             /* member of dust_scene (numbers, integers, bools, vec3, choices,
                                  strings, methods; the dust_material of FT_MATERIAL) */
    const choice_list *choice; /* FT_CHOICE */
    dust_effect_kind kind;     /* FT_EFFECT */
    const char *dflt;          /* what applies when absent (help text) */
} field;

#define OFF(member) offsetof(dust_scene, member)
#define ROFF(member) offsetof(proto_run_options, member)
#define MAX_SAFE_INTEGER 9007199254740991.0 /* 2^53 - 1 */

/* The six constants of a material object (FT_MATERIAL) at member m. */
#define MATERIAL_ROWS(prefix, m, when)                                                                     \
    {prefix ".radius", FT_NUMBER, when, F_REQUIRED | F_LO_OPEN, "m", 0, 1e-2, OFF(m.radius), NULL, 0, ""},  \
    {prefix ".density", FT_NUMBER, when, F_REQUIRED | F_LO_OPEN, "kg m^-3", 0, 1e5, OFF(m.density), NULL, 0, \
     ""},                                                                                                   \
    {prefix ".youngs_modulus", FT_NUMBER, when, F_REQUIRED | F_LO_OPEN, "Pa", 0, 1e13, OFF(m.youngs_modulus),\
     NULL, 0, ""},                                                                                          \
    {prefix ".poisson_ratio", FT_NUMBER, when, F_REQUIRED | F_LO_OPEN | F_HI_OPEN, "", 0, 0.5,              \
     OFF(m.poisson_ratio), NULL, 0, ""},                                                                    \
    {prefix ".surface_energy", FT_NUMBER, when, F_REQUIRED | F_LO_OPEN, "J m^-2", 0, 100,                   \
     OFF(m.surface_energy), NULL, 0, ""},                                                                   \
    {prefix ".critical_rolling_displacement", FT_NUMBER, when, F_REQUIRED | F_LO_OPEN, "m", 0, 1e-3,        \
     OFF(m.critical_rolling_displacement), NULL, 0, ""}

/* The two aggregates (target, projectile) share their rows; which rows
 * apply depends on the aggregate's method (the selector). */
#define AGG_ROWS(prefix, member, flags0, dflt0)                                                           \
    {prefix, FT_OBJECT, W_COLLISION, flags0, "", 0, 0, 0, NULL, 0, dflt0},                                \
    {prefix ".method", FT_METHOD, W_COLLISION, F_SELECTOR, "", 0, 0, OFF(collision.member.method), NULL, 0,\
     "\"cpe\""},                                                                                          \
    {prefix ".radius_over_r1", FT_NUMBER, W_AGG_CPE, F_REQUIRED, "", 1, 200,                             \
     OFF(collision.member.radius_over_r1), NULL, 0, ""},                                                  \
    {prefix ".filling_factor", FT_NUMBER, W_AGG_CPE, F_REQUIRED | F_LO_OPEN, "", 0, 0.74,                \
     OFF(collision.member.filling_factor), NULL, 0, ""},                                                  \
    {prefix ".coordination_number", FT_NUMBER, W_AGG_CPE, F_LO_OPEN, "", 0, 12,                          \
     OFF(collision.member.coordination_number), NULL, 0,                                                  \
     "none: random extraction (C about 6 at filling factor 0.4); set: the extraction is tuned to this "    \
     "mean C within 0.1 keeping its radial profile, or refused with the range reachable so"},             \
    {prefix ".n_particles", FT_INTEGER, W_AGG_BALLISTIC, F_REQUIRED, "", 1, 1048576,                     \
     OFF(collision.member.n_particles), NULL, 0, ""},                                                     \
    {prefix ".spacing", FT_CHOICE, W_AGG_BUILT, 0, "", 0, 0, OFF(collision.member.spacing),               \
     &choice_spacing, 0, "\"equilibrium\" (bonds 2 r1 - delta_0)"},                                       \
    {prefix ".cut", FT_CHOICE, W_AGG_CPE, 0, "", 0, 0, OFF(collision.member.cut), &choice_cut, 0,         \
     "\"centre\" (keep the lattice sites whose centre is inside R_agg; \"whole\": whose whole grain is, "  \
     "|x| + r1 <= R_agg; N = round(phi (R_agg/r1)^3) either way)"},                                       \
    {prefix ".lattice", FT_CHOICE, W_AGG_CPE, 0, "", 0, 0, OFF(collision.member.lattice), &choice_lattice, \
     0, "\"fcc\" (the close packing the sites are extracted from; \"hcp\": hexagonal, ABAB stacking; both "   \
     "with 12 neighbours at the bond length and a site at the centre)"},                                  \
    {prefix ".path", FT_STRING, W_AGG_FILE, 0, "", 0, DUST_SOURCE_PATH_MAX - 1, OFF(collision.member.path),\
     NULL, 0,                                                                                              \
     "none (path or job is required): a CSV file (x, y, z[, r]), a dustdem H5MD snapshot or checkpoint, "  \
     "or a run directory (its newest valid checkpoint); relative to the scene file's directory"},         \
    {prefix ".job", FT_STRING, W_AGG_FILE, F_JOB_ID, "", 0, DUST_JOB_ID_MAX - 1, OFF(collision.member.job),\
     NULL, 0, "none: a job of the job server (dustdemd serve), its final state (checkpoint or snapshot)"},\
    {prefix ".select", FT_CHOICE, W_AGG_FILE, 0, "", 0, 0, OFF(collision.member.select), &choice_select,  \
     0, "\"all\" (the particles must form one connected cluster; \"largest\": keep the largest, e.g. the " \
     "remnant of a collision)"},                                                                          \
    {prefix ".contact_tolerance", FT_NUMBER, W_AGG_FILE, 0, "m", 0, 1e-6,                                 \
     OFF(collision.member.contact_tolerance), NULL, 0,                                                    \
     "0.1 delta_c of the pair (0.99 delta_c for a snapshot): pairs nearer than r_i + r_j + tolerance are " \
     "contacts when the file lists none"},                                                                \
    {prefix ".filling_factor", FT_NUMBER, W_AGG_COMPRESSED, F_REQUIRED | F_LO_OPEN, "", 0,                \
     DUST_COMPRESS_PHI_MAX, OFF(collision.member.filling_factor), NULL, 0,                                \
     "compressed: the target phi(R_c), reached within 0.01; above the fluffy aggregate's own, at most "     \
     "random close packing"},                                                                             \
    {prefix ".from", FT_OBJECT, W_AGG_COMPRESSED, F_REQUIRED, "", 0, 0, 0, NULL, 0,                       \
     "compressed: the fluffy aggregate that is compressed"},                                              \
    {prefix ".from.method", FT_METHOD, W_AGG_COMPRESSED, F_REQUIRED | F_SELECTOR, "", 0, 0,               \
     OFF(collision.member.from_method), NULL, 0, "\"bpca\" or \"bcca\""},                                 \
    {prefix ".from.n_particles", FT_INTEGER, W_AGG_COMPRESSED, F_REQUIRED, "", 2, 1048576,                \
     OFF(collision.member.from_n_particles), NULL, 0, "N, exactly (the compressed aggregate's too)"},     \
    {prefix ".from.spacing", FT_CHOICE, W_AGG_COMPRESSED, 0, "", 0, 0, OFF(collision.member.from_spacing), \
     &choice_spacing, 0, "\"equilibrium\" (bonds 2 r1 - delta_0)"},                                       \
    {prefix ".wall_speed", FT_NUMBER, W_AGG_COMPRESSED, 0, "m/s", 0.01, 100,                              \
     OFF(collision.member.wall_speed), NULL, 0,                                                           \
     "2 (the spherical wall's inward speed; docs/aggregates.md, Compressed aggregates)"},                 \
    {prefix ".relax", FT_BOOL, W_COLLISION, F_SPARSE, "", 0, 0, OFF(collision.member.relax), NULL, 0,     \
     "false (true: relaxed to rest with damping before the collision, docs/aggregates.md)"},             \
    {prefix ".material", FT_MATERIAL, W_COLLISION, 0, "", 0, 0, OFF(collision.member.material), NULL, 0,  \
     "the scene's material"},                                                                             \
    MATERIAL_ROWS(prefix ".material", collision.member.material, W_COLLISION)

static const field fields[] = {
    {"material", FT_MATERIAL, W_ALWAYS, 0, "", 0, 0, OFF(material), NULL, 0,
     "\"ice\" (docs/materials.md)"},
    MATERIAL_ROWS("material", material, W_ALWAYS),

    {"effects", FT_OBJECT, W_ALWAYS, 0, "", 0, 0, 0, NULL, 0, "the full Wada model, no damping"},
    {"effects.normal", FT_EFFECT, W_ALWAYS, 0, "", 0, 0, 0, NULL, DUST_KIND_NORMAL, "\"jkr\""},
    {"effects.damping", FT_DAMPING, W_ALWAYS, 0, "", 0, 0, 0, NULL, DUST_KIND_DAMPING, "\"none\""},
    {"effects.damping.model", FT_EFFECT, W_ALWAYS, F_REQUIRED | F_SELECTOR, "", 0, 0, 0, NULL, DUST_KIND_DAMPING,
     ""},
    {"effects.damping.ratio", FT_NUMBER, W_VISCOUS, F_REQUIRED, "", 0, 100,
     OFF(effects.damping_ratio), NULL, 0, "zeta, ratio to critical damping (docs/model.md §9)"},
    {"effects.damping.t_vis", FT_NUMBER, W_VISCOELASTIC, F_REQUIRED, "s", 0, 1e-6,
     OFF(effects.t_vis), NULL, 0, "viscoelastic relaxation time (docs/model.md §9)"},
    {"effects.sliding", FT_EFFECT, W_ALWAYS, 0, "", 0, 0, 0, NULL, DUST_KIND_SLIDING, "\"wada\""},
    {"effects.rolling", FT_EFFECT, W_ALWAYS, 0, "", 0, 0, 0, NULL, DUST_KIND_ROLLING, "\"wada\""},
    {"effects.twisting", FT_EFFECT, W_ALWAYS, 0, "", 0, 0, 0, NULL, DUST_KIND_TWISTING, "\"wada\""},

    {"setup", FT_OBJECT, W_ALWAYS, F_REQUIRED, "", 0, 0, 0, NULL, 0, ""},
    {"setup.kind", FT_CHOICE, W_ALWAYS, F_REQUIRED | F_SELECTOR, "", 0, 0, OFF(kind), &choice_kind, 0, ""},

    {"setup.relative_velocity", FT_NUMBER, W_PAIR, F_REQUIRED | F_LO_OPEN, "m/s", 0, 1e4,
     OFF(pair.relative_velocity), NULL, 0, ""},
    {"setup.gap", FT_NUMBER, W_PAIR, 0, "m", 0, 1e-3, OFF(pair.gap), NULL, 0,
     "v dt (10 + 1/2): touching at mid-step"},
    {"setup.offset", FT_NUMBER, W_PAIR, 0, "m", -1e-3, 1e-3, OFF(pair.offset), NULL, 0, "0 (head-on)"},
    {"setup.spin_i", FT_VEC3, W_PAIR, 0, "rad/s", -1e12, 1e12, OFF(pair.spin_i), NULL, 0, "[0, 0, 0]"},
    {"setup.spin_j", FT_VEC3, W_PAIR, 0, "rad/s", -1e12, 1e12, OFF(pair.spin_j), NULL, 0, "[0, 0, 0]"},

    {"setup.relative_velocity", FT_NUMBER, W_COLLISION, F_REQUIRED | F_LO_OPEN, "m/s", 0, 1e4,
     OFF(collision.relative_velocity), NULL, 0, ""},
    {"setup.impact_parameter", FT_NUMBER, W_COLLISION, 0, "m", -1e-3, 1e-3, OFF(collision.impact_parameter),
     NULL, 0, "0 (head-on)"},
    {"setup.gap", FT_NUMBER, W_COLLISION, 0, "m", 0, 1e-3, OFF(collision.gap), NULL, 0, "0.5 r1"},
    {"setup.crossing_radius", FT_NUMBER, W_COLLISION, F_LO_OPEN, "m", 0, 1, OFF(collision.crossing_radius),
     NULL, 0,
     "the target's radius (cpe: radius_over_r1 r1; bpca, bcca: the characteristic radius expected for N; "
     "file: the measured characteristic radius): R_agg of T_R = R_agg / v (docs/model.md §16)"},
    {"setup.seed", FT_INTEGER, W_COLLISION, 0, "", 0, MAX_SAFE_INTEGER, OFF(collision.seed), NULL, 0,
     "the engine's default seed"},
    AGG_ROWS("setup.aggregate", aggregate, F_REQUIRED, ""),
    AGG_ROWS("setup.projectile", projectile, F_PROJECTILE, "same as setup.aggregate"),

    {"time_step", FT_NUMBER, W_ALWAYS, F_LO_OPEN, "t_c", 0, 1, OFF(time_step), NULL, 0,
     "0.05 (h = dt / t_c, docs/model.md §10; chosen in docs/accuracy.md)"},
    {"contact_creation", FT_CHOICE, W_ALWAYS, 0, "", 0, 0, OFF(creation), &choice_creation, 0,
     "\"substep\" (the first impulse corrected for the part of the step before detection; \"boundary\": "
     "docs/model.md §11 as written)"},

    {"engine", FT_CHOICE, W_ALWAYS, 0, "", 0, 0, OFF(engine), &choice_engine, 0,
     "\"cpu\" (the reference engine; \"cuda\": the GPU engine, docs/gpu.md; \"gpu-host\": the GPU engine's "
     "algorithms run serially on the CPU, for tests)"},

    {"stop", FT_OBJECT, W_ALWAYS, 0, "", 0, 0, 0, NULL, 0, "the rule of docs/model.md §16, strengthened (docs/stopping.md)"},
    {"stop.max_time", FT_NUMBER, W_ALWAYS, F_LO_OPEN, "s", 0, 1, OFF(stop.max_time), NULL, 0,
     "t_touch + 10 T_R"},
    {"stop.when_decided", FT_BOOL, W_ALWAYS, 0, "", 0, 0, OFF(stop.when_decided), NULL, 0,
     "the engine's default (stop once decided)"},
    {"stop.check_interval", FT_NUMBER, W_ALWAYS, F_LO_OPEN, "s", 0, 1, OFF(stop.check_interval), NULL, 0,
     "0.01 T_R"},
    {"stop.min_time", FT_NUMBER, W_ALWAYS, 0, "s", 0, 1, OFF(stop.min_time), NULL, 0, "t_touch + 2 T_R"},
    {"stop.quiet_window", FT_NUMBER, W_ALWAYS, 0, "s", 0, 1, OFF(stop.quiet_window), NULL, 0, "0.5 T_R"},
    {"stop.separation_gap", FT_NUMBER, W_ALWAYS, 0, "m", 0, 1e-3, OFF(stop.separation_gap), NULL, 0,
     "0.5 r1"},
    {"stop.stretch_tolerance", FT_NUMBER, W_ALWAYS, 0, "m", 0, 1e-3, OFF(stop.stretch_tolerance), NULL, 0,
     "0.05 r1"},
    {"stop.dissipation_rate", FT_NUMBER, W_ALWAYS, 0, "", 0, 1e9, OFF(stop.dissipation_rate), NULL, 0,
     "0.05 (inelastic work per T_R, in units of E_kin(0))"},
    {"stop.events", FT_CHOICE, W_ALWAYS, 0, "", 0, 0, OFF(stop.events), &choice_events, 0,
     "\"all\" (every contact made or broken is an event; \"outcome\": only a change of the contacts between "
     "target and projectile grains or of the fragments, docs/stopping.md)"},

    /* Run options (scene.h: proto_run_options): how the run is driven, not what it simulates. */
    {"checkpoint", FT_OBJECT, W_ALWAYS, F_RUN, "", 0, 0, 0, NULL, 0, "every 900 s of wall time, keep 2"},
    {"checkpoint.every_steps", FT_INTEGER, W_ALWAYS, F_RUN, "", 0, MAX_SAFE_INTEGER, ROFF(checkpoint_every_steps),
     NULL, 0, "0 (off)"},
    {"checkpoint.every_seconds", FT_NUMBER, W_ALWAYS, F_RUN, "s", 0, 1e9, ROFF(checkpoint_every_seconds), NULL, 0,
     "900 (wall time; 0: off)"},
    {"checkpoint.keep", FT_INTEGER, W_ALWAYS, F_RUN, "", 1, 1000, ROFF(checkpoint_keep), NULL, 0, "2"},
    {"checkpoint.stop_on_error", FT_BOOL, W_ALWAYS, F_RUN, "", 0, 0, ROFF(checkpoint_stop_on_error), NULL, 0,
     "false (report a failed checkpoint and keep running)"},
    {"snapshots", FT_OBJECT, W_ALWAYS, F_RUN, "", 0, 0, 0, NULL, 0, "none"},
    {"snapshots.every_steps", FT_INTEGER, W_ALWAYS, F_RUN, "", 0, MAX_SAFE_INTEGER, ROFF(snapshot_every_steps), NULL,
     0, "0 (off)"},
    {"diagnostics", FT_OBJECT, W_ALWAYS, F_RUN, "", 0, 0, 0, NULL, 0,
     "collisions: about 400 rows over stop.max_time, at least 50 steps apart; pairs: off"},
    {"diagnostics.every_steps", FT_INTEGER, W_ALWAYS, F_RUN, "", 0, MAX_SAFE_INTEGER,
     ROFF(diagnostics_every_steps), NULL, 0, "collisions: max(ceil(max_steps / 400), 50); pairs: 0 (off); 0: off"},
};

#define N_FIELDS (sizeof fields / sizeof fields[0])

/* Damping models that take a coefficient are those with a row conditioned
 * on them; this maps a model name to that condition. */
static field_when damping_when(const char *model)
{
    if (strcmp(model, "viscous") == 0)
        return W_VISCOUS;
    if (strcmp(model, "viscoelastic") == 0)
        return W_VISCOELASTIC;
    return W_ALWAYS;
}

/* ------------------------------------------------------ decoding context */

typedef struct ctx {
    dust_scene w;  /* working copy; given to the caller only on success */
    proto_run_options r; /* run options (rows flagged F_RUN), likewise */
    bool kind_set; /* setup.kind decoded (or, when encoding, always) */
    char *err;
    size_t errlen;
} ctx;

/* The aggregate a row of setup.aggregate.* or setup.projectile.* belongs to. */
static dust_aggregate_params *row_agg(dust_scene *w, const char *path)
{
    return strncmp(path, "setup.projectile", 16) == 0 ? &w->collision.projectile : &w->collision.aggregate;
}

static bool method_is(const dust_aggregate_params *a, const char *name)
{
    const char *m = a->method[0] ? a->method : "cpe";
    return strcmp(m, name) == 0;
}

static bool when_holds(const ctx *c, const field *f)
{
    const bool coll = c->kind_set && c->w.kind == DUST_SETUP_COLLISION;
    const dust_aggregate_params *a = row_agg((dust_scene *)&c->w, f->path);
    switch (f->when) {
    case W_ALWAYS:
        return true;
    case W_PAIR:
        return c->kind_set && c->w.kind == DUST_SETUP_PAIR;
    case W_COLLISION:
        return coll;
    case W_VISCOUS:
    case W_VISCOELASTIC:
        return damping_when(c->w.effects.name[DUST_KIND_DAMPING]) == f->when;
    case W_AGG_CPE:
        return coll && method_is(a, "cpe");
    case W_AGG_BALLISTIC:
        return coll && (method_is(a, "bpca") || method_is(a, "bcca"));
    case W_AGG_BUILT:
        return coll && (method_is(a, "cpe") || method_is(a, "bpca") || method_is(a, "bcca"));
    case W_AGG_FILE:
        return coll && method_is(a, "file");
    case W_AGG_COMPRESSED:
        return coll && method_is(a, "compressed");
    }
    return false;
}

/* The parent path of a row ("" for top-level keys) is the text before the
 * last '.'; its key is the text after. */
static const char *row_key(const field *f)
{
    const char *dot = strrchr(f->path, '.');
    return dot ? dot + 1 : f->path;
}

static bool row_under(const field *f, const char *parent)
{
    size_t plen = (size_t)(row_key(f) - f->path); /* includes the '.' when nested */
    size_t want = strlen(parent);
    if (want == 0)
        return plen == 0;
    return plen == want + 1 && memcmp(f->path, parent, want) == 0;
}

static bool row_is(const field *f, const char *parent, const char *key)
{
    return row_under(f, parent) && strcmp(row_key(f), key) == 0;
}

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

static dust_status fail(ctx *c, const char *fmt, ...) PRINTF_LIKE(2, 3);
static dust_status fail(ctx *c, const char *fmt, ...)
{
    if (c->err != NULL && c->errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(c->err, c->errlen, fmt, ap);
        va_end(ap);
    }
    return DUST_EINVAL;
}

/* "scene" or "scene.<path>" into buf. */
static const char *full_path(char *buf, size_t cap, const char *path)
{
    snprintf(buf, cap, "%s%s%s", "scene", path[0] ? "." : "", path);
    return buf;
}

/* "(0, 0.74]" */
static const char *range_text(char *buf, size_t cap, const field *f)
{
    char lo[40], hi[40];
    snprintf(buf, cap, "%c%s, %s%c", (f->flags & F_LO_OPEN) ? '(' : '[',
             proto_json_format_double(lo, sizeof lo, f->min), proto_json_format_double(hi, sizeof hi, f->max),
             (f->flags & F_HI_OPEN) ? ')' : ']');
    return buf;
}

static bool in_range(const field *f, double v)
{
    bool lo = (f->flags & F_LO_OPEN) ? v > f->min : v >= f->min;
    bool hi = (f->flags & F_HI_OPEN) ? v < f->max : v <= f->max;
    return lo && hi;
}

/* "a, b, c" of the names at(arg, 0), at(arg, 1), ... until NULL. */
static const char *name_list(char *buf, size_t cap, const char *(*at)(const void *arg, int i), const void *arg)
{
    size_t n = 0;
    buf[0] = '\0';
    for (int i = 0; at(arg, i) != NULL && n < cap; i++) {
        int w = snprintf(buf + n, cap - n, "%s%s", i ? ", " : "", at(arg, i));
        if (w < 0)
            break;
        n += (size_t)w;
    }
    return buf;
}

static const char *effect_at(const void *arg, int i)
{
    return dust_effect_registered(*(const dust_effect_kind *)arg, i);
}

static const char *method_at(const void *arg, int i)
{
    (void)arg;
    return dust_aggregate_method_registered(i);
}

static const char *preset_at(const void *arg, int i)
{
    (void)arg;
    const dust_material_preset *p = dust_material_preset_at(i);
    return p ? p->name : NULL;
}

/* The registered names of an effect kind: "wada, none". */
static const char *effect_list(char *buf, size_t cap, dust_effect_kind k)
{
    return name_list(buf, cap, effect_at, &k);
}

/* The registered aggregate methods: "cpe, bpca, bcca, compressed, file". */
static const char *method_list(char *buf, size_t cap)
{
    return name_list(buf, cap, method_at, NULL);
}

/* The material presets: "ice, silicate, ...". */
static const char *preset_list(char *buf, size_t cap)
{
    return name_list(buf, cap, preset_at, NULL);
}

/* The name and "set" flag that go with the dust_material of an FT_MATERIAL
 * row (the scene's, or an aggregate's). */
static char *material_name_at(dust_scene *w, const field *f)
{
    if (strcmp(f->path, "material") == 0)
        return w->material_name;
    return row_agg(w, f->path)->material_name;
}

static bool *material_set_at(dust_scene *w, const field *f)
{
    return strcmp(f->path, "material") == 0 ? NULL : &row_agg(w, f->path)->material_set;
}

static bool effect_known(dust_effect_kind k, const char *name)
{
    for (int i = 0; dust_effect_registered(k, i) != NULL; i++)
        if (strcmp(dust_effect_registered(k, i), name) == 0)
            return true;
    return false;
}

/* ---------------------------------------------------------------- decode */

static dust_status walk_object(ctx *c, const cJSON *obj, const char *path);

/* Where a row's value is stored: the scene, or the run options (F_RUN). */
static char *field_at(ctx *c, const field *f)
{
    return ((f->flags & F_RUN) ? (char *)&c->r : (char *)&c->w) + f->offset;
}

static double *num_at(ctx *c, const field *f)
{
    return (double *)(void *)field_at(c, f);
}

static dust_status check_number(ctx *c, const field *f, const char *where, const cJSON *v, double *out)
{
    char val[40], rng[100];
    if (!cJSON_IsNumber(v))
        return fail(c, "%s must be a number%s%s%s, got %s", where, f->unit[0] ? " (" : "", f->unit,
                    f->unit[0] ? ")" : "", proto_json_type_name(v));
    if (!isfinite(v->valuedouble))
        return fail(c, "%s must be finite, got %s", where, proto_json_format_double(val, sizeof val, v->valuedouble));
    if (!in_range(f, v->valuedouble))
        return fail(c, "%s must be in %s%s%s, got %s", where, range_text(rng, sizeof rng, f), f->unit[0] ? " " : "",
                    f->unit,
                    proto_json_format_double(val, sizeof val, v->valuedouble));
    *out = v->valuedouble;
    return DUST_OK;
}

static dust_status set_effect(ctx *c, const field *f, const char *where, const cJSON *v)
{
    char list[200], q[48];
    if (!cJSON_IsString(v))
        return fail(c, "%s must be a string naming an effect (known: %s), got %s", where,
                    effect_list(list, sizeof list, f->kind), proto_json_type_name(v));
    if (!effect_known(f->kind, v->valuestring))
        return fail(c, "%s: unknown effect '%s' (known: %s)", where, proto_json_quote(q, sizeof q, v->valuestring),
                    effect_list(list, sizeof list, f->kind));
    /* Registered names fit (dust.h: DUST_EFFECT_NAME_MAX). */
    snprintf(c->w.effects.name[f->kind], DUST_EFFECT_NAME_MAX, "%s", v->valuestring);
    return DUST_OK;
}

static dust_status set_choice(ctx *c, const field *f, const char *where, const cJSON *v)
{
    const choice_list *cl = f->choice;
    char q[48], list[120];
    size_t n = 0;
    list[0] = '\0';
    for (int i = 0; i < cl->n; i++)
        n += (size_t)snprintf(list + n, sizeof list - n, "%s\"%s\"", i ? ", " : "", cl->names[i]);
    if (!cJSON_IsString(v))
        return fail(c, "%s must be one of %s, got %s", where, list, proto_json_type_name(v));
    for (int i = 0; i < cl->n; i++) {
        if (strcmp(v->valuestring, cl->names[i]) != 0)
            continue;
        switch (cl->store) {
        case CS_SETUP_KIND:
            c->w.kind = (dust_setup_kind)cl->values[i];
            c->kind_set = true;
            break;
        case CS_SPACING:
            *(dust_spacing *)(void *)((char *)&c->w + f->offset) = (dust_spacing)cl->values[i];
            break;
        case CS_CREATION:
            c->w.creation = (dust_creation)cl->values[i];
            break;
        case CS_SELECT:
            *(dust_select *)(void *)((char *)&c->w + f->offset) = (dust_select)cl->values[i];
            break;
        case CS_ENGINE:
            c->w.engine = (dust_engine)cl->values[i];
            break;
        case CS_CUT:
            *(dust_cpe_cut *)(void *)((char *)&c->w + f->offset) = (dust_cpe_cut)cl->values[i];
            break;
        case CS_LATTICE:
            *(dust_cpe_lattice *)(void *)((char *)&c->w + f->offset) = (dust_cpe_lattice)cl->values[i];
            break;
        case CS_EVENTS:
            c->w.stop.events = (dust_stop_events)cl->values[i];
            break;
        }
        return DUST_OK;
    }
    return fail(c, "%s must be one of %s, got '%s'", where, list, proto_json_quote(q, sizeof q, v->valuestring));
}

/* A damping given as a bare string must name a model without coefficients;
 * otherwise name the coefficient that is missing. */
static dust_status check_bare_damping(ctx *c, const char *where)
{
    const char *model = c->w.effects.name[DUST_KIND_DAMPING];
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        if (!row_under(f, "effects.damping") || (f->flags & F_SELECTOR) || !(f->flags & F_REQUIRED) ||
            !when_holds(c, f))
            continue;
        char p[128];
        return fail(c, "%s is required for damping '%s': write %s as {\"model\": \"%s\", \"%s\": ...}",
                    full_path(p, sizeof p, f->path), model, where, model, row_key(f));
    }
    return DUST_OK;
}

static dust_status apply_field(ctx *c, const field *f, const cJSON *v)
{
    char where[128];
    full_path(where, sizeof where, f->path);
    switch (f->type) {
    case FT_OBJECT:
        if (!cJSON_IsObject(v))
            return fail(c, "%s must be an object, got %s", where, proto_json_type_name(v));
        if (f->flags & F_PROJECTILE)
            c->w.collision.projectile_differs = true;
        return walk_object(c, v, f->path);

    case FT_NUMBER:
        return check_number(c, f, where, v, num_at(c, f));

    case FT_INTEGER: {
        char val[40], rng[100];
        if (!cJSON_IsNumber(v))
            return fail(c, "%s must be an integer, got %s", where, proto_json_type_name(v));
        double d = v->valuedouble; /* never valueint: it saturates at INT_MAX */
        if (!isfinite(d) || d != floor(d) || !in_range(f, d))
            return fail(c, "%s must be an integer in %s, got %s", where, range_text(rng, sizeof rng, f),
                        proto_json_format_double(val, sizeof val, d));
        *(uint64_t *)(void *)field_at(c, f) = (uint64_t)d;
        return DUST_OK;
    }

    case FT_BOOL:
        if (!cJSON_IsBool(v))
            return fail(c, "%s must be true or false, got %s", where, proto_json_type_name(v));
        *(bool *)(void *)field_at(c, f) = cJSON_IsTrue(v) != 0;
        return DUST_OK;

    case FT_VEC3: {
        double tmp[3];
        if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 3)
            return fail(c, "%s must be an array of 3 numbers%s%s%s, got %s", where, f->unit[0] ? " (" : "", f->unit,
                        f->unit[0] ? ")" : "",
                        cJSON_IsArray(v) ? "an array of another length" : proto_json_type_name(v));
        int i = 0;
        for (const cJSON *e = v->child; e != NULL; e = e->next, i++) {
            char wi[140];
            snprintf(wi, sizeof wi, "%s[%d]", where, i);
            dust_status st = check_number(c, f, wi, e, &tmp[i]);
            if (st != DUST_OK)
                return st;
        }
        memcpy(num_at(c, f), tmp, sizeof tmp);
        return DUST_OK;
    }

    case FT_CHOICE:
        return set_choice(c, f, where, v);

    case FT_EFFECT:
        return set_effect(c, f, where, v);

    case FT_MATERIAL: {
        dust_material *mat = (dust_material *)(void *)field_at(c, f);
        char *name = material_name_at(&c->w, f);
        bool *set = material_set_at(&c->w, f);
        if (cJSON_IsString(v)) {
            char q[48], list[200];
            const dust_material_preset *pr = dust_material_preset_find(v->valuestring);
            if (pr == NULL)
                return fail(c, "%s: unknown material '%s' (presets: %s; or give an object with radius, density, "
                               "youngs_modulus, poisson_ratio, surface_energy, critical_rolling_displacement)",
                            where, proto_json_quote(q, sizeof q, v->valuestring), preset_list(list, sizeof list));
            *mat = pr->material;
            snprintf(name, DUST_MATERIAL_NAME_MAX, "%s", pr->name);
            if (set)
                *set = true;
            return DUST_OK;
        }
        if (!cJSON_IsObject(v))
            return fail(c, "%s must be a preset name or an object, got %s", where, proto_json_type_name(v));
        snprintf(name, DUST_MATERIAL_NAME_MAX, "custom");
        if (set)
            *set = true;
        return walk_object(c, v, f->path);
    }

    case FT_METHOD: {
        char q[48], list[120];
        method_list(list, sizeof list);
        if (!cJSON_IsString(v))
            return fail(c, "%s must be one of %s, got %s", where, list, proto_json_type_name(v));
        if (dust_aggregate_method_description(v->valuestring) == NULL || v->valuestring[0] == '\0')
            return fail(c, "%s: unknown method '%s' (known: %s)", where, proto_json_quote(q, sizeof q, v->valuestring),
                        list);
        snprintf((char *)field_at(c, f), DUST_AGGREGATE_NAME_MAX, "%s", v->valuestring);
        return DUST_OK;
    }

    case FT_STRING: {
        if (!cJSON_IsString(v))
            return fail(c, "%s must be a string, got %s", where, proto_json_type_name(v));
        size_t len = strlen(v->valuestring);
        if (len == 0 || len > (size_t)f->max)
            return fail(c, "%s must be 1 to %.0f bytes long, got %zu", where, f->max, len);
        for (size_t i = 0; i < len; i++) {
            unsigned char ch = (unsigned char)v->valuestring[i];
            bool ok = (f->flags & F_JOB_ID) ? ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                                               (ch >= '0' && ch <= '9') || ch == '_' || ch == '-')
                                            : ch >= 0x20 && ch != 0x7f;
            if (!ok)
                return fail(c, "%s: byte %zu is not allowed here%s", where, i,
                            (f->flags & F_JOB_ID) ? " (a job id is [A-Za-z0-9_-])" : " (a control character)");
        }
        memcpy(field_at(c, f), v->valuestring, len + 1);
        return DUST_OK;
    }

    case FT_DAMPING:
        if (cJSON_IsString(v)) {
            dust_status st = set_effect(c, f, where, v);
            return st != DUST_OK ? st : check_bare_damping(c, where);
        }
        if (!cJSON_IsObject(v))
            return fail(c, "%s must be \"none\" or an object {\"model\": ..., <coefficient>: ...}, got %s", where,
                        proto_json_type_name(v));
        return walk_object(c, v, f->path);
    }
    return DUST_EINTERNAL;
}

/* The row for (parent, key) under the current conditions, or NULL; *exists
 * tells whether some row with that path exists under other conditions. */
static const field *find_row(const ctx *c, const char *parent, const char *key, bool *exists)
{
    *exists = false;
    for (size_t i = 0; i < N_FIELDS; i++) {
        if (!row_is(&fields[i], parent, key))
            continue;
        *exists = true;
        if (when_holds(c, &fields[i]))
            return &fields[i];
    }
    return NULL;
}

/* Why a row of the given path does not apply, for a message. */
static const char *condition_text(char *buf, size_t cap, const ctx *c, const char *path)
{
    if ((strncmp(path, "setup.aggregate", 15) == 0 || strncmp(path, "setup.projectile", 16) == 0) &&
        c->w.kind == DUST_SETUP_COLLISION) {
        const dust_aggregate_params *a = row_agg((dust_scene *)&c->w, path);
        snprintf(buf, cap, "method '%s'", a->method[0] ? a->method : "cpe");
    } else if (strncmp(path, "setup", 5) == 0)
        snprintf(buf, cap, "setup.kind '%s'", c->w.kind == DUST_SETUP_PAIR ? "pair" : "collision");
    else
        snprintf(buf, cap, "damping model '%s'", c->w.effects.name[DUST_KIND_DAMPING]);
    return buf;
}

static dust_status unknown_key(ctx *c, const char *path, const char *key, bool exists)
{
    char where[128], q[48], known[400], cond[80];
    full_path(where, sizeof where, path);
    if (exists)
        return fail(c, "%s.%s does not apply to %s", where, proto_json_quote(q, sizeof q, key),
                    condition_text(cond, sizeof cond, c, path));
    size_t n = 0;
    known[0] = '\0';
    for (size_t i = 0; i < N_FIELDS && n < sizeof known; i++) {
        if (!row_under(&fields[i], path) || !when_holds(c, &fields[i]))
            continue;
        int w = snprintf(known + n, sizeof known - n, "%s%s", n ? ", " : "", row_key(&fields[i]));
        if (w < 0)
            break;
        n += (size_t)w;
    }
    return fail(c, "%s: unknown key '%s' (known: %s)", where, proto_json_quote(q, sizeof q, key), known);
}

static dust_status walk_object(ctx *c, const cJSON *obj, const char *path)
{
    bool seen[N_FIELDS];
    memset(seen, 0, sizeof seen);

    /* 1. selectors first: their siblings' conditions depend on them */
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        if (!(f->flags & F_SELECTOR) || !row_under(f, path))
            continue;
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, row_key(f));
        if (v == NULL) {
            char p[128];
            if (f->flags & F_REQUIRED)
                return fail(c, "%s is required", full_path(p, sizeof p, f->path));
            continue;
        }
        dust_status st = apply_field(c, f, v);
        if (st != DUST_OK)
            return st;
    }

    /* 2. every member: known, applicable, not repeated */
    for (const cJSON *m = obj->child; m != NULL; m = m->next) {
        const char *key = m->string != NULL ? m->string : "";
        bool exists;
        const field *f = find_row(c, path, key, &exists);
        if (f == NULL)
            return unknown_key(c, path, key, exists);
        size_t idx = (size_t)(f - fields);
        if (seen[idx]) {
            char where[128], q[48];
            return fail(c, "%s: duplicate key '%s'", full_path(where, sizeof where, path), proto_json_quote(q, sizeof q, key));
        }
        seen[idx] = true;
        if (f->flags & F_SELECTOR)
            continue; /* applied in pass 1 (that was the first occurrence) */
        dust_status st = apply_field(c, f, m);
        if (st != DUST_OK)
            return st;
    }

    /* 3. required members that are missing */
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        if (!(f->flags & F_REQUIRED) || seen[i] || !row_under(f, path) || !when_holds(c, f))
            continue;
        char p[128];
        return fail(c, "%s is required", full_path(p, sizeof p, f->path));
    }
    return DUST_OK;
}

proto_run_options proto_run_options_default(void)
{
    proto_run_options r;
    memset(&r, 0, sizeof r);
    r.checkpoint_every_seconds = NAN;
    r.diagnostics_every_steps = PROTO_DIAG_UNSET;
    return r;
}

dust_status proto_scene_parse(const char *json, size_t len, dust_scene *out, char *err, size_t errlen)
{
    return proto_scene_parse_run(json, len, out, NULL, err, errlen);
}

dust_status proto_scene_parse_run(const char *json, size_t len, dust_scene *out, proto_run_options *run, char *err,
                                  size_t errlen)
{
    ctx c;
    memset(&c, 0, sizeof c);
    c.w = dust_scene_default();
    c.r = proto_run_options_default();
    c.err = err;
    c.errlen = errlen;
    if (err != NULL && errlen > 0)
        err[0] = '\0';

    if (json == NULL || len == 0)
        return fail(&c, "scene is empty");
    if (len > PROTO_SCENE_MAX_BYTES)
        return fail(&c, "scene is %zu bytes, more than the limit of %u", len, (unsigned)PROTO_SCENE_MAX_BYTES);
    char perr[200];
    cJSON *root = proto_json_parse_document(json, len, "scene", perr, sizeof perr);
    if (root == NULL)
        return fail(&c, "%s", perr);

    dust_status st = walk_object(&c, root, "");
    cJSON_Delete(root);
    if (st != DUST_OK)
        return st;

    /* Cross-field checks owned by the engine. */
    char msg[256];
    st = dust_material_check(&c.w.material, "scene.material", msg, sizeof msg);
    if (st != DUST_OK)
        return fail(&c, "%s", msg);
    st = dust_effects_check(&c.w.effects, msg, sizeof msg);
    if (st != DUST_OK) /* the engine names fields from "effects." on */
        return fail(&c, "scene%s%s", strncmp(msg, "effects", 7) == 0 ? "." : ".effects: ", msg);

    *out = c.w;
    if (run != NULL)
        *run = c.r;
    return DUST_OK;
}

/* ---------------------------------------------------------------- encode */

/* The preset an FT_MATERIAL row names (its name and constants agree), or
 * NULL: written as an object. */
static const dust_material_preset *material_preset_of(const dust_scene *s, const field *f)
{
    const char *name = material_name_at((dust_scene *)s, f);
    const dust_material_preset *p = dust_material_preset_find(name);
    const dust_material *m = (const dust_material *)(const void *)((const char *)s + f->offset);
    return p != NULL && dust_material_is_preset(m, p) ? p : NULL;
}

/* Whether some non-selector row under path applies (used for the damping
 * object form: a model with coefficient rows is written as an object). */
static bool has_coefficients(const ctx *c, const char *path)
{
    for (size_t i = 0; i < N_FIELDS; i++)
        if (row_under(&fields[i], path) && !(fields[i].flags & F_SELECTOR) && when_holds(c, &fields[i]))
            return true;
    return false;
}

static bool emit_object(const ctx *c, cJSON *obj, const char *path);

/* Adds the row's value to obj; true on success or when the row is left out. */
static bool emit_field(const ctx *c, cJSON *obj, const field *f)
{
    const dust_scene *s = &c->w;
    const char *key = row_key(f);
    const char *at = (const char *)s + f->offset;
    switch (f->type) {
    case FT_OBJECT: {
        if ((f->flags & F_PROJECTILE) && !s->collision.projectile_differs)
            return true;
        cJSON *sub = cJSON_CreateObject();
        if (sub == NULL || !emit_object(c, sub, f->path)) {
            cJSON_Delete(sub);
            return false;
        }
        if (sub->child == NULL && !(f->flags & F_REQUIRED)) {
            cJSON_Delete(sub); /* nothing set: leave the optional object out */
            return true;
        }
        return proto_json_add(obj, key, sub) != NULL;
    }
    case FT_NUMBER: {
        double v;
        memcpy(&v, at, sizeof v);
        if (!isfinite(v))
            return true; /* unset (NaN): the default applies */
        return proto_json_add_number(obj, key, v) != NULL;
    }
    case FT_INTEGER: {
        uint64_t v;
        memcpy(&v, at, sizeof v);
        return proto_json_add_uint(obj, key, v) != NULL;
    }
    case FT_BOOL: {
        bool v;
        memcpy(&v, at, sizeof v);
        if (!v && (f->flags & F_SPARSE))
            return true;
        return cJSON_AddBoolToObject(obj, key, v) != NULL;
    }
    case FT_VEC3: {
        double v[3];
        memcpy(v, at, sizeof v);
        if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]))
            return true;
        return proto_json_add(obj, key, proto_json_number_array(v, 3)) != NULL;
    }
    case FT_CHOICE: {
        const choice_list *cl = f->choice;
        int value = 0;
        if (cl->store == CS_SETUP_KIND)
            value = (int)s->kind;
        else if (cl->store == CS_SPACING)
            value = (int)*(const dust_spacing *)(const void *)at;
        else if (cl->store == CS_CREATION)
            value = (int)s->creation;
        else if (cl->store == CS_SELECT)
            value = (int)*(const dust_select *)(const void *)at;
        else if (cl->store == CS_ENGINE)
            value = (int)s->engine;
        else if (cl->store == CS_CUT)
            value = (int)*(const dust_cpe_cut *)(const void *)at;
        else if (cl->store == CS_LATTICE)
            value = (int)*(const dust_cpe_lattice *)(const void *)at;
        else if (cl->store == CS_EVENTS)
            value = (int)s->stop.events;
        for (int i = 0; i < cl->n; i++)
            if (cl->values[i] == value)
                return cJSON_AddStringToObject(obj, key, cl->names[i]) != NULL;
        return true; /* a value with no name: leave it out, the decoder will say what is missing */
    }
    case FT_EFFECT:
        if (memchr(s->effects.name[f->kind], '\0', DUST_EFFECT_NAME_MAX) == NULL)
            return true;
        return cJSON_AddStringToObject(obj, key, s->effects.name[f->kind]) != NULL;
    case FT_METHOD:
        if (memchr(at, '\0', DUST_AGGREGATE_NAME_MAX) == NULL)
            return true;
        return cJSON_AddStringToObject(obj, key, at[0] ? at : "cpe") != NULL;
    case FT_STRING:
        if (memchr(at, '\0', (size_t)f->max + 1) == NULL || at[0] == '\0')
            return true; /* unset */
        return cJSON_AddStringToObject(obj, key, at) != NULL;
    case FT_MATERIAL:
    case FT_DAMPING: {
        const bool *set = f->type == FT_MATERIAL ? material_set_at((dust_scene *)s, f) : NULL;
        if (set != NULL && !*set)
            return true; /* an aggregate without its own material: the scene's */
        const dust_material_preset *pr = f->type == FT_MATERIAL ? material_preset_of(s, f) : NULL;
        bool as_string = f->type == FT_MATERIAL ? pr != NULL : !has_coefficients(c, f->path);
        if (as_string)
            return cJSON_AddStringToObject(obj, key, f->type == FT_MATERIAL ? pr->name
                                                                            : s->effects.name[f->kind]) != NULL;
        cJSON *sub = cJSON_CreateObject();
        if (sub == NULL || !emit_object(c, sub, f->path)) {
            cJSON_Delete(sub);
            return false;
        }
        return proto_json_add(obj, key, sub) != NULL;
    }
    }
    return false;
}

static bool emit_object(const ctx *c, cJSON *obj, const char *path)
{
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        if (!row_under(f, path) || !when_holds(c, f) || (f->flags & F_RUN))
            continue;
        if (!emit_field(c, obj, f))
            return false;
    }
    return true;
}

cJSON *proto_scene_to_json(const dust_scene *sc)
{
    ctx c;
    memset(&c, 0, sizeof c);
    c.w = *sc;
    c.kind_set = true;
    cJSON *root = cJSON_CreateObject();
    if (root == NULL || !emit_object(&c, root, "")) {
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}

static char *canonical_run_text(const dust_scene *sc, bool *resolved)
{
    dust_scene w = *sc;
    w.engine = DUST_ENGINE_CPU;
    *resolved = dust_scene_resolve(&w, NULL, 0) == DUST_OK;
    if (!*resolved)
        return NULL;
    cJSON *o = proto_scene_to_json(&w);
    char *t = o != NULL ? cJSON_PrintUnformatted(o) : NULL;
    cJSON_Delete(o);
    return t;
}

dust_status proto_scene_same_run(const dust_scene *a, const dust_scene *b, bool *same)
{
    *same = false;
    bool ra, rb;
    char *ta = canonical_run_text(a, &ra), *tb = canonical_run_text(b, &rb);
    dust_status st = DUST_OK;
    if ((ra && ta == NULL) || (rb && tb == NULL))
        st = DUST_ENOMEM;
    else if (ra && rb)
        *same = strcmp(ta, tb) == 0;
    cJSON_free(ta);
    cJSON_free(tb);
    return st;
}

/* ------------------------------------------------------------ key lookup */

bool proto_scene_key_find(const char *path, proto_scene_key *out)
{
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        if (strcmp(f->path, path) != 0)
            continue;
        proto_scene_key k;
        memset(&k, 0, sizeof k);
        switch (f->type) {
        case FT_OBJECT:
            k.type = PROTO_KEY_OBJECT;
            break;
        case FT_NUMBER:
            k.type = PROTO_KEY_NUMBER;
            break;
        case FT_INTEGER:
            k.type = PROTO_KEY_INTEGER;
            break;
        case FT_BOOL:
            k.type = PROTO_KEY_BOOL;
            break;
        case FT_VEC3:
            k.type = PROTO_KEY_VEC3;
            break;
        case FT_CHOICE:
        case FT_EFFECT:
        case FT_METHOD:
        case FT_STRING:
            k.type = PROTO_KEY_STRING;
            break;
        case FT_MATERIAL:
        case FT_DAMPING:
            k.type = PROTO_KEY_MIXED;
            break;
        }
        k.run_option = (f->flags & F_RUN) != 0;
        k.unit = f->unit;
        k.min = f->min;
        k.max = f->max;
        if (out != NULL)
            *out = k;
        return true;
    }
    return false;
}

const char *proto_scene_keys_under(const char *parent, char *buf, size_t cap)
{
    size_t n = 0;
    if (cap > 0)
        buf[0] = '\0';
    for (size_t i = 0; i < N_FIELDS && n < cap; i++) {
        if (!row_under(&fields[i], parent))
            continue;
        const char *key = row_key(&fields[i]);
        bool seen = false; /* rows of one path under several conditions */
        for (size_t j = 0; j < i && !seen; j++)
            seen = row_under(&fields[j], parent) && strcmp(row_key(&fields[j]), key) == 0;
        if (seen)
            continue;
        int w = snprintf(buf + n, cap - n, "%s%s", n ? ", " : "", key);
        if (w < 0)
            break;
        n += (size_t)w;
    }
    return buf;
}

/* ------------------------------------------------------------------ help */

static const char *type_text(const field *f)
{
    switch (f->type) {
    case FT_OBJECT:
        return "object";
    case FT_NUMBER:
        return "number";
    case FT_INTEGER:
        return "integer";
    case FT_BOOL:
        return "boolean";
    case FT_VEC3:
        return "[3 numbers]";
    case FT_CHOICE:
        return "string";
    case FT_EFFECT:
        return "effect name";
    case FT_MATERIAL:
        return "preset name | object";
    case FT_DAMPING:
        return "string | object";
    case FT_METHOD:
        return "method name";
    case FT_STRING:
        return "string";
    }
    return "";
}

static const char *when_text(field_when w)
{
    switch (w) {
    case W_ALWAYS:
        return "";
    case W_PAIR:
        return " (kind pair)";
    case W_COLLISION:
        return " (kind collision)";
    case W_VISCOUS:
        return " (model viscous)";
    case W_VISCOELASTIC:
        return " (model viscoelastic)";
    case W_AGG_CPE:
        return " (method cpe)";
    case W_AGG_BALLISTIC:
        return " (method bpca, bcca)";
    case W_AGG_BUILT:
        return " (method cpe, bpca, bcca)";
    case W_AGG_FILE:
        return " (method file)";
    case W_AGG_COMPRESSED:
        return " (method compressed)";
    }
    return "";
}

size_t proto_scene_describe(char *buf, size_t cap)
{
    size_t n = 0;
    char tmp[1024];
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        char extra[300] = "";
        if (f->type == FT_NUMBER || f->type == FT_INTEGER || f->type == FT_VEC3) {
            char rng[100];
            snprintf(extra, sizeof extra, " in %s%s%s", range_text(rng, sizeof rng, f), f->unit[0] ? " " : "",
                     f->unit);
        } else if (f->type == FT_CHOICE) {
            size_t k = 0;
            k += (size_t)snprintf(extra, sizeof extra, ", one of");
            for (int j = 0; j < f->choice->n && k < sizeof extra; j++)
                k += (size_t)snprintf(extra + k, sizeof extra - k, "%s \"%s\"", j ? "," : "", f->choice->names[j]);
        } else if (f->type == FT_EFFECT || f->type == FT_DAMPING) {
            char list[200];
            snprintf(extra, sizeof extra, " (registered: %s)", effect_list(list, sizeof list, f->kind));
        } else if (f->type == FT_METHOD) {
            char list[200];
            snprintf(extra, sizeof extra, " (registered: %s)", method_list(list, sizeof list));
        } else if (f->type == FT_MATERIAL) {
            char list[200];
            snprintf(extra, sizeof extra, " (presets: %s)", preset_list(list, sizeof list));
        } else if (f->type == FT_STRING) {
            snprintf(extra, sizeof extra, " of at most %.0f bytes%s", f->max, (f->flags & F_JOB_ID) ? " of [A-Za-z0-9_-]" : "");
        }
        int w;
        if (f->flags & F_REQUIRED)
            w = snprintf(tmp, sizeof tmp, "  %-40s %s%s, required%s\n", f->path, type_text(f), extra,
                         when_text(f->when));
        else
            w = snprintf(tmp, sizeof tmp, "  %-40s %s%s%s%s%s%s\n", f->path, type_text(f), extra, when_text(f->when),
                         (f->flags & F_RUN) ? " (run option)" : "", f->dflt[0] ? "; default " : "", f->dflt);
        if (w < 0)
            continue;
        if (n < cap)
            snprintf(buf + n, cap - n, "%s", tmp);
        n += (size_t)w < sizeof tmp ? (size_t)w : sizeof tmp - 1;
    }
    if (cap > 0 && n >= cap)
        buf[cap - 1] = '\0';
    else if (cap > 0 && N_FIELDS == 0)
        buf[0] = '\0';
    return n;
}
