/*
 * scene.h -- the scene file format: JSON <-> dust_scene.
 *
 * A scene file is one JSON object.  Its keys are a contract shared by the
 * daemon, the client and every stored result; they are defined once, in the
 * field table of scene.c, which lists for every key its full path, JSON type,
 * unit, allowed range and whether it is required.  Summary (units SI, the time
 * step in units of t_c, docs/model.md §10):
 *
 *   material   a preset name ("ice", "silicate", ...: dust_material_preset_at)
 *              | { radius, density, youngs_modulus, poisson_ratio,
 *                  surface_energy, critical_rolling_displacement }
 *              (optional, default "ice"; the object form needs every key)
 *   effects    { normal, damping, sliding, rolling, twisting } (each optional;
 *              default: the full Wada model without damping).  damping is
 *              "none" or an object { "model": "viscous", "ratio": zeta } |
 *              { "model": "viscoelastic", "t_vis": s }.
 *   setup      { "kind": "pair", relative_velocity, gap?, offset?, spin_i?,
 *                spin_j? }
 *            | { "kind": "collision", relative_velocity, impact_parameter?,
 *                gap?, crossing_radius?, seed?,
 *                aggregate: { method? ("cpe" | "bpca" | "bcca" | "compressed" | "file"),
 *                             cpe: radius_over_r1, filling_factor,
 *                                  coordination_number?, spacing?
 *                             bpca, bcca: n_particles, spacing?
 *                             file: path | job, select?, contact_tolerance?
 *                             compressed: from { method ("bpca" | "bcca"),
 *                                  n_particles, spacing? }, filling_factor,
 *                                  wall_speed?
 *                             relax? (any method; encoded only when true)
 *                             material? (as the scene's material) },
 *                projectile? (same keys as aggregate; absent: the aggregate) }
 *              (the keys of an aggregate depend on its method, a selector
 *              like setup.kind: rows conditioned on the method)
 *   time_step  h = dt / t_c (optional)
 *   contact_creation  "boundary" | "substep" (optional; dust.h dust_creation)
 *   stop       { max_time?, when_decided?, check_interval?, min_time?,
 *                quiet_window?, separation_gap? }
 *   checkpoint { every_steps?, every_seconds?, keep?, stop_on_error? }  (run option)
 *   snapshots  { every_steps? }                                         (run option)
 *   diagnostics { every_steps? }                                        (run option)
 *
 * Run options say how a run is driven (checkpoints, snapshots), not what it
 * simulates: they are decoded into proto_run_options, never into dust_scene,
 * are not part of the resolved scene (proto_scene_to_json leaves them out)
 * and change no result.
 *
 * Optional numbers that are absent stay NaN ("use the default"), and
 * dust_scene_resolve fills them; see dust.h.
 *
 * Error messages name the full path of the offending field, starting at
 * "scene", e.g. "scene.setup.aggregate.filling_factor must be in (0, 0.74],
 * got 1.2".  Like all of proto/, these functions never print and never exit.
 */
#ifndef PROTO_SCENE_H
#define PROTO_SCENE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

#include "dust.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest scene text proto_scene_parse accepts, bytes.  Scenes are a few
 * hundred bytes; the cap bounds the work done on hostile input. */
#define PROTO_SCENE_MAX_BYTES (1u << 20)

/* Parses and validates a scene.  Starts from dust_scene_default() and
 * overlays the JSON; every field is checked against the field table (type,
 * range, unknown and duplicate keys), then the effects and the material are
 * checked by the engine (dust_effects_check, dust_material_check).  Physics
 * that depends on several fields together (stability of the time step,
 * overlaps) is left to dust_scene_resolve.
 *
 * json need not be NUL-terminated; len is its length in bytes.
 * On success writes *out and returns DUST_OK.  On failure returns DUST_EINVAL
 * (DUST_ENOMEM if cJSON ran out of memory), writes a message into err and
 * leaves *out unchanged. */
dust_status proto_scene_parse(const char *json, size_t len, dust_scene *out, char *err, size_t errlen);

/* The run options of a scene file (keys "checkpoint", "snapshots" and
 * "diagnostics"; ranges
 * in the field table of scene.c).  Unset values keep the defaults of
 * proto_run_options_default, which the runner (daemon/run/run.c) interprets. */
typedef struct proto_run_options {
    uint64_t checkpoint_every_steps;  /* checkpoint.every_steps; 0: off (default) */
    double checkpoint_every_seconds;  /* checkpoint.every_seconds, wall s; 0: off; NaN: unset */
    uint64_t checkpoint_keep;         /* checkpoint.keep, >= 1; 0: unset */
    bool checkpoint_stop_on_error;    /* checkpoint.stop_on_error (default false) */
    uint64_t snapshot_every_steps;    /* snapshots.every_steps; 0: off (default) */
    uint64_t diagnostics_every_steps; /* diagnostics.every_steps (DIR/diagnostics.csv); 0: off;
                                         PROTO_DIAG_UNSET: the runner's default (docs/diagnostics.md) */
} proto_run_options;

/* diagnostics.every_steps not given (no parsed value can be this large). */
#define PROTO_DIAG_UNSET UINT64_MAX

/* Every run option unset. */
proto_run_options proto_run_options_default(void);

/* proto_scene_parse that also returns the run options (run may be NULL: they
 * are then validated and dropped).  On failure *run is unchanged too. */
dust_status proto_scene_parse_run(const char *json, size_t len, dust_scene *out, proto_run_options *run, char *err,
                                  size_t errlen);

/* The scene as a JSON object with the same keys: every field that is set is
 * written (a resolved scene has them all), fields still NaN are left out, so
 * that proto_scene_parse of the printed object gives back the identical
 * scene, bit for bit (doubles are written with 17 significant digits).
 * Returns NULL when out of memory.  Free with cJSON_Delete. */
cJSON *proto_scene_to_json(const dust_scene *sc);

/* Whether two scenes are the same run: the one test of scene identity
 * (`dustdemd run --resume-or-start` against a checkpoint or a finished
 * result, the job server's recovery of a job's checkpoints, a campaign
 * report's results).  Both are resolved again by this build
 * (dust_scene_resolve is idempotent), so a scene read back from a
 * checkpoint or result of an older build takes this build's default for a
 * key added since; the engine is set aside (not physics: a checkpoint of
 * one engine continues on another); then their canonical texts
 * (proto_scene_to_json) are compared.  A scene with a "file" aggregate must
 * come resolved with its particle set (dust_scene_resolve_loaded), as both
 * sides of every caller do.  *same is false when either does not resolve.
 * DUST_ENOMEM when out of memory (then *same is false). */
dust_status proto_scene_same_run(const dust_scene *a, const dust_scene *b, bool *same);

/* What a dotted scene path is, read from the field table (campaign files
 * vary scene keys by path and must know which ones exist). */
typedef enum proto_scene_key_type {
    PROTO_KEY_OBJECT = 1, /* an object of further keys ("setup", "stop") */
    PROTO_KEY_NUMBER,     /* a finite number within [min, max] */
    PROTO_KEY_INTEGER,    /* a whole number within [min, max] */
    PROTO_KEY_BOOL,
    PROTO_KEY_VEC3,       /* an array of 3 numbers */
    PROTO_KEY_STRING,     /* a name from a fixed list (setup.kind, an effect, ...) */
    PROTO_KEY_MIXED       /* a string or an object (material, effects.damping) */
} proto_scene_key_type;

typedef struct proto_scene_key {
    proto_scene_key_type type;
    bool run_option;      /* checkpoint.*, snapshots.*, diagnostics.*: how a run is driven, not what it simulates */
    const char *unit;     /* SI unit of numbers; "" dimensionless or not a number */
    double min, max;      /* range of numbers and integers */
} proto_scene_key;

/* Looks up a dotted path below "scene" (e.g. "setup.aggregate.radius_over_r1");
 * false when no row of the table has that path.  A path that exists under
 * several conditions (setup.relative_velocity for pairs and collisions)
 * reports its first row. */
bool proto_scene_key_find(const char *path, proto_scene_key *out);

/* The keys directly below a parent path ("" for the top level), as
 * "kind, relative_velocity, ..." into buf (truncated to cap); for messages
 * that list what exists.  Returns buf. */
const char *proto_scene_keys_under(const char *parent, char *buf, size_t cap);

/* Writes a plain-text description of every scene field (path, type, unit,
 * range, default) into buf, NUL-terminated and truncated to cap bytes.
 * Returns the length the full text needs (like snprintf). */
size_t proto_scene_describe(char *buf, size_t cap);

#ifdef __cplusplus
}
#endif
#endif /* PROTO_SCENE_H */
