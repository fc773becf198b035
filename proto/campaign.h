/*
 * campaign.h -- the campaign file: a study as one object (the Cartesian
 * product of varied scene keys, times a number of runs with their own
 * aggregates), parsed, validated and expanded into the scene of every run.
 *
 *   { "name": "size-study",
 *     "base_seed": 12345,                                  (optional)
 *     "description": "...",                                (optional)
 *     "scene": { ...a scene, without the keys that vary... },
 *     "vary": { "setup.aggregate.radius_over_r1": [30, 40, 50, 60, 70],
 *               "setup.relative_velocity": { "log10_from": 0, "log10_to": 1, "count": 11 },
 *               "runs": 4 },
 *     "report": { "group_by": "setup.aggregate.radius_over_r1",     (optional)
 *                 "x": "setup.relative_velocity" } }
 *
 * name      1 to PROTO_CAMPAIGN_NAME_MAX characters of [A-Za-z0-9_-], the
 *           first a letter or digit: it is the campaign's id and the prefix
 *           of its run ids, so it names folders and never a path.
 * vary      each member but "runs" is a dotted path of a scene key (any key
 *           of the scene field table, proto/scene.c, except setup.seed,
 *           objects and run options), mapped to a non-empty list of distinct
 *           values (any JSON the key accepts), or, for numeric keys, a range
 *           generator: {"from", "to", "count"} (linear) or {"log10_from",
 *           "log10_to", "count"} (10^x, evenly spaced in x); count values,
 *           both ends included (value i = from + (to - from) i / (count - 1)).
 *           "runs" (integer, 1 to PROTO_CAMPAIGN_MAX_RUNS_PER_POINT, default
 *           1) is the number of runs per point.  The points are the Cartesian
 *           product of the lists in the order of the keys, the first key
 *           varying slowest; a campaign without keys has one point.
 * scene     the scene every point starts from; it may not set a varied key
 *           or setup.seed.  Run options (checkpoint, snapshots) pass through
 *           to every run.
 * report    which varied key groups the statistics (default: the first key
 *           when there are two or more, else none: one group) and which is
 *           the x axis of the per-point figure (default: the last key).
 *
 * Seeds.  Every run gets its own aggregates: the seed of run k (1-based) at
 * a point is splitmix64-mixed from the base (base_seed, or an FNV-1a hash of
 * the name), an FNV-1a hash of the point's canonical text ("path=value\n"
 * for each key, values as exact JSON), and k, cut to 53 bits (JSON
 * integers).  It depends on the point's values, not its position, so a
 * point keeps its seeds when another value is added to a list.  It is
 * written into the run's scene as setup.seed.  Two runs of one campaign
 * with the same seed are refused (a 2^-53 chance; change base_seed).
 *
 * Runs, in order: point 0 run 1..k, point 1 run 1..k, ...  The id of a run
 * (also its job id in the daemon and its folder in `dustdemd campaign
 * expand`) is "<name>-p<point>-r<k>", the point zero-padded to the width
 * of the largest point index.
 *
 * Validation is total: every point's scene is parsed (proto_scene_parse)
 * and resolved (dust_scene_resolve, so its physics is checked) before the
 * campaign is accepted, and at most PROTO_CAMPAIGN_MAX_RUNS runs are
 * allowed (checked before anything is expanded).  Messages name the field:
 * "campaign.vary.setup.relative_velocity: an empty list", "campaign point 3
 * (setup.aggregate.radius_over_r1 = 300): scene.setup.aggregate.
 * radius_over_r1 must be in [1, 200], got 300".
 *
 * Identity: two campaign documents are the same campaign when their
 * canonical texts (compact, every number "%.17g") are equal, i.e. the same
 * JSON up to whitespace and the spelling of numbers.
 *
 * Like all of proto/, nothing here prints, exits or touches files.
 * Objects: proto_campaign_parse / proto_campaign_destroy(&c).
 */
#ifndef PROTO_CAMPAIGN_H
#define PROTO_CAMPAIGN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"
#include "messages.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PROTO_CAMPAIGN_MAX_BYTES (1u << 20)
#define PROTO_CAMPAIGN_NAME_MAX 40           /* so that "<name>-p<point>-r<k>" fits a job id */
#define PROTO_CAMPAIGN_MAX_KEYS 8
#define PROTO_CAMPAIGN_MAX_RUNS 10000        /* runs of one campaign (points x runs) */
#define PROTO_CAMPAIGN_MAX_RUNS_PER_POINT 1000
#define PROTO_CAMPAIGN_PATH_MAX 96           /* a dotted scene path */
#define PROTO_CAMPAIGN_TEXT_MAX 512          /* description */

/* One varied key and its values. */
typedef struct proto_campaign_key {
    char path[PROTO_CAMPAIGN_PATH_MAX + 1];
    proto_scene_key info;  /* what the scene table says of the path */
    size_t n_values;
    char **values;         /* each value as exact compact JSON text */
    double *numbers;       /* the value as a number, NaN when it is not one */
} proto_campaign_key;

/* One run of the campaign. */
typedef struct proto_campaign_run {
    char id[PROTO_JOB_ID_MAX + 1]; /* "<name>-p<point>-r<k>" */
    size_t point;                  /* index of its point */
    unsigned run;                  /* k, 1 ... runs */
    uint64_t seed;                 /* setup.seed of its scene (0 for pair scenes, which draw none) */
    char *scene_json;              /* its scene: exact compact text, seed included */
    dust_scene scene;              /* the same, decoded (not resolved) */
    dust_scene resolved;           /* resolved (every default filled in) */
} proto_campaign_run;

typedef struct proto_campaign {
    char name[PROTO_CAMPAIGN_NAME_MAX + 1];
    char description[PROTO_CAMPAIGN_TEXT_MAX + 1];
    bool base_seed_set;
    uint64_t base_seed;
    size_t n_keys;
    proto_campaign_key keys[PROTO_CAMPAIGN_MAX_KEYS];
    size_t n_points;
    size_t runs_per_point;
    size_t *point_values;          /* n_points x n_keys: index into keys[k].values */
    size_t n_runs;                 /* n_points x runs_per_point */
    proto_campaign_run *runs;      /* in the order above */
    int group_key;                 /* index into keys of report.group_by; -1 none (one group) */
    int x_key;                     /* index into keys of report.x; -1 none */
    char *text;                    /* canonical text of the document (identity) */
} proto_campaign;

/* Parses, validates and expands a campaign document (len bytes, need not be
 * NUL-terminated).  On success *out is a new campaign and DUST_OK is
 * returned; on failure DUST_EINVAL (DUST_ENOMEM when out of memory), err
 * names the field, and *out is untouched. */
dust_status proto_campaign_parse(const char *json, size_t len, proto_campaign **out, char *err, size_t errlen);

void proto_campaign_destroy(proto_campaign **c);

/* The exact JSON text of key k's value at point p, and its number (NaN
 * when not a number). */
const char *proto_campaign_value(const proto_campaign *c, size_t point, size_t key);
double proto_campaign_number(const proto_campaign *c, size_t point, size_t key);

/* "setup.aggregate.radius_over_r1 = 30, setup.relative_velocity = 1.2589254117941673"
 * (or "the scene" without keys) into buf; returns buf. */
const char *proto_campaign_point_text(const proto_campaign *c, size_t point, char *buf, size_t cap);

/* The run with this id, or NULL. */
const proto_campaign_run *proto_campaign_find_run(const proto_campaign *c, const char *id);

/* The seed rule above, for tests and tools: base, the point's canonical
 * text, k. */
uint64_t proto_campaign_seed(uint64_t base, const char *point_text, unsigned k);

/* FNV-1a, 64 bits, of a NUL-terminated string (the default base is this of
 * the name). */
uint64_t proto_campaign_hash(const char *s);

#ifdef __cplusplus
}
#endif
#endif /* PROTO_CAMPAIGN_H */
