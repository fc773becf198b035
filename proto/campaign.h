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
 * Threshold search (issue 20, docs/campaigns.md "Threshold search").  A
 * campaign may carry "search" beside "vary":
 *
 *   "search": { "key": "setup.aggregate.filling_factor", "range": [0.40, 0.70],
 *               "target": 0.5, "budget": 40, "batch": 2, "precision": 0.02,
 *               "success": ["sticking"],                    (optional)
 *               "pooled": false }                           (optional)
 *
 * key       a real-valued scene key (PROTO_KEY_NUMBER of the field table;
 *           not setup.seed, not a run option, not varied, not set in
 *           campaign.scene): the one key along which each group's threshold
 *           is located.
 * range     [lo, hi], finite, lo < hi, inside the key's limits in the field
 *           table; every group's scene is parsed and resolved at lo and at
 *           hi before the campaign is accepted (validation stays total).
 * target    the success probability that defines the threshold, in (0, 1);
 *           default 0.5.
 * budget    the most runs per group, an integer in [1,
 *           PROTO_CAMPAIGN_SEARCH_MAX_BUDGET] (required); groups x budget is
 *           at most PROTO_CAMPAIGN_MAX_RUNS.
 * batch     runs of a group in flight at once, an integer in [1,
 *           min(budget, PROTO_CAMPAIGN_SEARCH_MAX_BATCH)]; default 1.
 * precision stop a group once the posterior sd of its threshold is at or
 *           below it: a number in (0, hi - lo) (required).
 * min_runs  the precision rule stops a group only once it has at least this
 *           many outcomes (success or failure): an integer in [0, budget];
 *           default min(PROTO_CAMPAIGN_SEARCH_MIN_RUNS, budget).  A few
 *           outcomes that happen to be separable make a wide transition look
 *           sharp (docs/search.md).
 * success   the outcome classes counted as a success (1), a non-empty list
 *           of distinct names from "sticking", "bouncing", "fragmentation",
 *           not all three; default ["sticking"] (a fragmentation is then not
 *           a success).
 * pooled    true: also fit x_c(g) = a + b ln g across the groups (the
 *           report's); needs exactly one varied key, numeric, every value
 *           > 0, at least two values.  Default false.
 * With search, "vary" is optional (absent: one group), "vary.runs" is
 * refused (a group's runs are the search's budget), and the groups are the
 * points of vary.
 *
 * Slots.  A search campaign pre-declares, per group (point) p, budget run
 * slots k = 1..budget: c->runs holds n_points x budget entries with the ids
 * ("<name>-p<point>-r<k>") and seeds of a grid campaign with runs = budget
 * (the seed from the base, the group's point text and k, as above), but a
 * slot's value x of the search key is only known once the search chooses
 * it (SEARCH_DESIGN: the slot rule of search/search.h, dust_search_plan).
 * So a slot in c->runs has scene_json NULL and x NaN; its scene and
 * resolved hold the group's scene at x = lo (for cost estimates only).
 * proto_campaign_slot builds slot i's scene for a chosen x: x is rounded
 * to the grid lo + n (hi - lo) PROTO_CAMPAIGN_SEARCH_QUANTUM (as
 * dust_search_round does, bit for bit: proto_campaign_search_round) and
 * written as "%.17g", so the same x
 * always gives the same scene text, hence the same job.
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
#define PROTO_CAMPAIGN_SEARCH_MAX_BUDGET PROTO_CAMPAIGN_MAX_RUNS_PER_POINT /* runs per group of a search */
#define PROTO_CAMPAIGN_SEARCH_MAX_BATCH 32 /* search slots of a group in flight (DUST_SEARCH_MAX_BATCH) */
#define PROTO_CAMPAIGN_SEARCH_MIN_RUNS 16 /* default of search.min_runs (DUST_SEARCH_DEFAULT_MIN_RUNS) */
#define PROTO_CAMPAIGN_SEARCH_QUANTUM 1e-9 /* a chosen x is rounded to lo + n (hi - lo) this */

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
    double x;                      /* a search slot's value of the search key; NaN otherwise and while
                                      not chosen */
    char *scene_json;              /* its scene: exact compact text, seed included (NULL: a search slot
                                      in proto_campaign.runs, not chosen yet) */
    dust_scene scene;              /* the same, decoded (not resolved) */
    dust_scene resolved;           /* resolved (every default filled in) */
} proto_campaign_run;

/* The search block (above); on is false for a grid campaign. */
typedef struct proto_campaign_search {
    bool on;
    char key[PROTO_CAMPAIGN_PATH_MAX + 1];
    proto_scene_key info;          /* what the scene table says of the key */
    double lo, hi;                 /* range */
    double target;
    size_t budget, batch;
    double precision;
    size_t min_runs;               /* the precision rule needs this many outcomes */
    unsigned success;              /* bit (1u << dust_outcome) per outcome class counted as a success */
    bool pooled;
} proto_campaign_search;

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
    proto_campaign_search search;  /* search.on: a threshold search (runs_per_point = budget) */
    char **point_scenes;           /* search: per point, the exact text of its scene without the
                                      search key and the seed; NULL for a grid campaign */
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

/* Search campaigns.  x clamped to [lo, hi] and rounded to the grid
 * lo + n (hi - lo) PROTO_CAMPAIGN_SEARCH_QUANTUM (idempotent); NaN stays NaN. */
double proto_campaign_search_round(const proto_campaign *c, double x);

/* The search value of a result's outcome class: 1 when it is one of
 * search.success, 0 when it is another class ("sticking", "bouncing",
 * "fragmentation"), -1 when it is none of them (e.g. "" or unknown). */
int proto_campaign_search_outcome(const proto_campaign *c, const char *outcome);

/* Slot `run` (an index into c->runs) of a search campaign with the search
 * key set to x (rounded as above): *out gets the slot's id, point, run,
 * seed, x (rounded), scene_json (malloc'd: free with
 * proto_campaign_run_clear), scene and resolved.  DUST_EINVAL with err
 * naming the field ("campaign.search: x = nan is not a number", "campaign
 * group 2 (...) at setup.relative_velocity = 3: scene...") when x is not
 * finite, the campaign is no search, run is out of range, or the scene is
 * refused; DUST_ENOMEM; *out is then cleared. */
dust_status proto_campaign_slot(const proto_campaign *c, size_t run, double x, proto_campaign_run *out, char *err,
                                size_t errlen);

/* The expected cost of a run of group `point` at x, for the search's
 * information-per-cost chooser: N x steps of the slot's resolved scene
 * (dust_scene_particle_estimate, ceil(stop.max_time / dt)), as the job
 * server's cost model predicts work (daemon/serve/campaigns.h); a pure
 * function of (campaign, point, x).  1 when the scene cannot be built. */
double proto_campaign_search_cost(const proto_campaign *c, size_t point, double x);

/* Frees what proto_campaign_slot put into r (scene_json) and clears it. */
void proto_campaign_run_clear(proto_campaign_run *r);

#ifdef __cplusplus
}
#endif
#endif /* PROTO_CAMPAIGN_H */
