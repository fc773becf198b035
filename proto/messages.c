/*
 * messages.c -- the protocol table and its three walks: decode, encode,
 * list (format and rules: messages.h; for people: PROTOCOL.md).
 *
 * The table `rows` holds one row per field: the set of messages it belongs
 * to (a bit per (op, request|reply)), its path ("load.running",
 * "jobs[].step"; "jobs[]" is an element of the array "jobs"), JSON type,
 * flags (required, nullable, open object), unit, range (numbers), length
 * (strings) or element count (arrays), default, and where it is stored:
 * an offset into proto_msg, or into proto_job_status for rows under
 * "jobs[]".  No function below knows a key name except the envelope
 * ("v", "op", "req", "ok"), which is read first so that a reply to a bad
 * message can still say what it answers.
 *
 * Decoding (walk): every member of every object is looked up by (message,
 * parent path, key); no row means an unknown key, refused in a request and
 * skipped in a reply (so that a client reads the replies of a newer daemon,
 * which may carry keys added since; inside open objects -- the result
 * document, whose full key set is proto/result.h's -- in both),
 * a row seen twice is a duplicate (cJSON keeps duplicates and its look-up
 * returns the first, so they are caught here), and required rows not seen
 * are reported.  The walk only descends into rows, so its depth is the
 * table's, whatever the input's.
 *
 * Exact numbers: cJSON stores each number as the double strtod gives for
 * its text, but prints it with 15 digits when that re-reads "close enough".
 * Subtrees that are passed on (the scene, the result document) are
 * therefore re-printed with every number as "%.17g" raw text (proto_json_exact_text, json.h),
 * which re-reads to the same double: a scene submitted to the daemon is the
 * same scene, bit for bit, as the file it came from.
 *
 * Encoding (emit) walks the same rows and checks every value against them
 * before writing it, so the daemon and the client refuse the same things.
 * An optional nullable row whose value is unknown is left out (absent and
 * null read the same), so a reply carries newer keys only when they say
 * something.
 */
#include "messages.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "campaign.h"
#include "json.h"
#include "result.h"
#include "scene.h"

/* ------------------------------------------------------------ the table */

typedef enum mtype {
    MT_OBJECT,  /* a JSON object whose members are further rows */
    MT_STRING,  /* a string of [min, max] bytes of the row's class */
    MT_CHOICE,  /* a string from the row's choice list, stored as an enum */
    MT_STATES,  /* an array of [min, max] job state names, stored as a bit set */
    MT_INT,     /* a whole number in [min, max] (|v| < 2^53), int64_t */
    MT_NUMBER,  /* a finite number in [min, max], double */
    MT_BOOL,
    MT_INTS,    /* an array of at most max integers >= 1 (fragment sizes) */
    MT_OBJECTS, /* an array of at most max objects of element kind `kind` (rows under "<path>[]") */
    MT_SCENE,   /* a scene object (proto/scene.h), numbers exact */
    MT_RESULT,  /* the result document (open object), kept verbatim */
    MT_ENERGY,  /* an energy book of the result document (proto/result.h), stored as dust_energy */
    MT_BLOB,    /* a string of at most max bytes, malloc'd (char * at off); absent: NULL */
    MT_CAMPAIGN /* a campaign document (proto/campaign.h): parsed (proto_campaign * at off), exact text at aux */
} mtype;

enum {
    M_REQUIRED = 1 << 0,
    M_NULLABLE = 1 << 1, /* null allowed: PROTO_NONE / NaN */
    M_OPEN = 1 << 2,     /* object: keys without a row are allowed (and ignored) */
    M_TEXT = 1 << 3,     /* MT_SCENE: also keep the exact text (char * at aux) */
    M_IF_TRUE = 1 << 4   /* MT_BOOL: sent only when true */
};

typedef enum sclass { SC_ID, SC_TEXT, SC_ASCII } sclass;
typedef enum choice_id { CH_NONE, CH_OP, CH_STATE, CH_CODE, CH_OUTCOME } choice_id;

typedef struct mrow {
    unsigned msgs;     /* RQ(op) | RP(op) ... */
    const char *path;
    mtype type;
    unsigned flags;
    const char *unit;  /* SI; "" if none */
    double min, max;   /* range, length in bytes, or element count */
    double dflt;       /* MT_INT / MT_NUMBER when absent */
    size_t off;        /* proto_msg member (proto_job_status under "jobs[]") */
    size_t aux;        /* MT_INTS, MT_OBJECTS: the count member; MT_RESULT, MT_CAMPAIGN: the text */
    int kind;          /* sclass (MT_STRING), choice_id (MT_CHOICE) or elem_id (MT_OBJECTS) */
} mrow;

/* The element kinds of MT_OBJECTS arrays: their struct and the path of their rows. */
typedef enum elem_id { EL_JOB, EL_RUN, EL_CAMPAIGN, EL_GROUP } elem_id;

#define RQ(op) (1u << (2 * (op)))
#define RP(op) (1u << (2 * (op) + 1))
#define CS PROTO_OP_CAMPAIGN_SUBMIT
#define CST PROTO_OP_CAMPAIGN_STATUS
#define CL PROTO_OP_CAMPAIGN_LIST
#define CC PROTO_OP_CAMPAIGN_CANCEL
#define ALL_RQ                                                                                             \
    (RQ(PROTO_OP_PING) | RQ(PROTO_OP_SUBMIT) | RQ(PROTO_OP_STATUS) | RQ(PROTO_OP_RESULT) | RQ(PROTO_OP_CANCEL) | \
     RQ(PROTO_OP_LIST) | RQ(CS) | RQ(CST) | RQ(CL) | RQ(CC))
#define ALL_RP                                                                                             \
    (RP(PROTO_OP_PING) | RP(PROTO_OP_SUBMIT) | RP(PROTO_OP_STATUS) | RP(PROTO_OP_RESULT) | RP(PROTO_OP_CANCEL) | \
     RP(PROTO_OP_LIST) | RP(CS) | RP(CST) | RP(CL) | RP(CC) | RP(PROTO_OP_ERROR))
#define JOBS_RP (RP(PROTO_OP_STATUS) | RP(PROTO_OP_LIST))

#define M(member) offsetof(proto_msg, member)
#define J(member) offsetof(proto_job_status, member)
#define R(member) offsetof(proto_run_status, member)
#define S(member) offsetof(proto_campaign_summary, member)
#define G(member) offsetof(proto_search_group, member)
#define BIG DBL_MAX
#define UINT_MAX_JSON PROTO_MAX_INT

static const mrow rows[] = {
    /* envelope */
    {ALL_RQ | ALL_RP, "v", MT_INT, M_REQUIRED, "", 1, UINT_MAX_JSON, PROTO_VERSION, M(v), 0, 0},
    {ALL_RQ | ALL_RP, "op", MT_CHOICE, M_REQUIRED, "", 0, 0, 0, M(op), 0, CH_OP},
    {ALL_RQ | ALL_RP, "req", MT_STRING, 0, "", 1, PROTO_REQ_ID_MAX, 0, M(req), 0, SC_ASCII},
    {ALL_RP, "ok", MT_BOOL, M_REQUIRED, "", 0, 0, 0, M(ok), 0, 0},

    /* submit */
    {RQ(PROTO_OP_SUBMIT), "scene", MT_SCENE, M_REQUIRED | M_TEXT, "", 0, 0, 0, M(scene), M(scene_json), 0},
    {RQ(PROTO_OP_SUBMIT) | RQ(PROTO_OP_STATUS), "job", MT_STRING, 0, "", 1, PROTO_JOB_ID_MAX, 0, M(job), 0, SC_ID},
    {RQ(PROTO_OP_SUBMIT), "name", MT_STRING, 0, "", 0, PROTO_NAME_MAX, 0, M(name), 0, SC_TEXT},
    {RQ(PROTO_OP_SUBMIT) | RQ(CS), "priority", MT_INT, 0, "", PROTO_PRIORITY_MIN, PROTO_PRIORITY_MAX, 0, M(priority),
     0, 0},
    {RQ(PROTO_OP_RESULT) | RQ(PROTO_OP_CANCEL) | RP(PROTO_OP_SUBMIT) | RP(PROTO_OP_RESULT) | RP(PROTO_OP_CANCEL),
     "job", MT_STRING, M_REQUIRED, "", 1, PROTO_JOB_ID_MAX, 0, M(job), 0, SC_ID},
    {RQ(PROTO_OP_RESULT), "diagnostics", MT_BOOL, M_IF_TRUE, "", 0, 0, 0, M(diagnostics), 0, 0},
    {RP(PROTO_OP_RESULT), "diagnostics", MT_BLOB, 0, "", 0, PROTO_DIAGNOSTICS_MAX, 0, M(diagnostics_csv), 0, 0},
    {RP(PROTO_OP_SUBMIT) | RP(CS), "existing", MT_BOOL, M_REQUIRED, "", 0, 0, 0, M(existing), 0, 0},
    {RP(PROTO_OP_SUBMIT) | RP(PROTO_OP_CANCEL) | RP(CS) | RP(CST) | RP(CC), "state", MT_CHOICE, M_REQUIRED, "", 0, 0,
     0, M(state), 0, CH_STATE},

    /* list request */
    {RQ(PROTO_OP_LIST), "states", MT_STATES, 0, "", 1, PROTO_STATE_COUNT, 0, M(states), 0, 0},
    {RQ(PROTO_OP_LIST), "name_prefix", MT_STRING, 0, "", 0, PROTO_NAME_MAX, 0, M(name_prefix), 0, SC_TEXT},
    {RQ(PROTO_OP_LIST), "limit", MT_INT, 0, "", 1, PROTO_MAX_JOBS, PROTO_LIST_DEFAULT, M(limit), 0, 0},

    /* ping reply */
    {RP(PROTO_OP_PING), "version", MT_STRING, M_REQUIRED, "", 1, PROTO_VERSION_TEXT_MAX, 0, M(version), 0, SC_ASCII},
    {RP(PROTO_OP_PING), "protocol", MT_INT, M_REQUIRED, "", 1, UINT_MAX_JSON, PROTO_VERSION, M(protocol), 0, 0},
    {RP(PROTO_OP_PING), "uptime", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, M(uptime), 0, 0},
    {RP(PROTO_OP_PING), "load", MT_OBJECT, M_REQUIRED, "", 0, 0, 0, 0, 0, 0},
    {RP(PROTO_OP_PING), "load.workers", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(workers), 0, 0},
    {RP(PROTO_OP_PING), "load.threads_per_job", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(threads_per_job), 0,
     0},
    {RP(PROTO_OP_PING), "load.running", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(running), 0, 0},
    {RP(PROTO_OP_PING), "load.queued", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(queued), 0, 0},
    {RP(PROTO_OP_PING), "load.jobs", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(jobs_total), 0, 0},
    {RP(PROTO_OP_PING), "load.max_queued", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(max_queued), 0, 0},
    {RP(PROTO_OP_PING), "load.max_particles", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(max_particles), 0, 0},

    /* status and list replies: one object per job */
    {JOBS_RP, "jobs", MT_OBJECTS, M_REQUIRED, "", 0, PROTO_MAX_JOBS, 0, M(jobs), M(n_jobs), EL_JOB},
    {JOBS_RP, "jobs[].job", MT_STRING, M_REQUIRED, "", 1, PROTO_JOB_ID_MAX, 0, J(job), 0, SC_ID},
    {JOBS_RP, "jobs[].name", MT_STRING, 0, "", 0, PROTO_NAME_MAX, 0, J(name), 0, SC_TEXT},
    {JOBS_RP, "jobs[].state", MT_CHOICE, M_REQUIRED, "", 0, 0, 0, J(state), 0, CH_STATE},
    {JOBS_RP, "jobs[].priority", MT_INT, M_REQUIRED, "", PROTO_PRIORITY_MIN, PROTO_PRIORITY_MAX, 0, J(priority), 0,
     0},
    {JOBS_RP, "jobs[].n_particles", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, J(n_particles), 0, 0},
    {JOBS_RP, "jobs[].step", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, J(step), 0, 0},
    {JOBS_RP, "jobs[].max_steps", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, J(max_steps), 0, 0},
    {JOBS_RP, "jobs[].time", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, J(time), 0, 0},
    {JOBS_RP, "jobs[].max_time", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, J(max_time), 0, 0},
    {JOBS_RP, "jobs[].fraction", MT_NUMBER, M_REQUIRED, "", 0, 1, 0, J(fraction), 0, 0},
    {JOBS_RP, "jobs[].steps_per_s", MT_NUMBER, M_REQUIRED | M_NULLABLE, "1/s", 0, BIG, 0, J(steps_per_s), 0, 0},
    {JOBS_RP, "jobs[].eta_s", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, J(eta_s), 0, 0},
    /* optional (absent = null): status files and daemons from before they existed still read */
    {JOBS_RP, "jobs[].decidable_step", MT_INT, M_NULLABLE, "", 0, UINT_MAX_JSON, 0, J(decidable_step), 0, 0},
    {JOBS_RP, "jobs[].decidable_time", MT_NUMBER, M_NULLABLE, "s", 0, BIG, 0, J(decidable_time), 0, 0},
    {JOBS_RP, "jobs[].eta_decidable_s", MT_NUMBER, M_NULLABLE, "s", 0, BIG, 0, J(eta_decidable_s), 0, 0},
    {JOBS_RP, "jobs[].contacts", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, J(contacts), 0, 0},
    {JOBS_RP, "jobs[].n_largest", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, J(n_largest), 0, 0},
    {JOBS_RP, "jobs[].checkpoint_step", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0,
     J(checkpoint_step), 0, 0},
    {JOBS_RP, "jobs[].checkpoint_time", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, J(checkpoint_time), 0,
     0},
    {JOBS_RP, "jobs[].submitted", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, J(submitted), 0, 0},
    {JOBS_RP, "jobs[].started", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, J(started), 0, 0},
    {JOBS_RP, "jobs[].finished", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, J(finished), 0, 0},
    {JOBS_RP, "jobs[].wall_seconds", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, J(wall_seconds), 0, 0},
    {JOBS_RP, "jobs[].resumed_step", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, J(resumed_step), 0,
     0},
    {JOBS_RP, "jobs[].message", MT_STRING, 0, "", 0, PROTO_TEXT_MAX, 0, J(message), 0, SC_TEXT},
    {JOBS_RP, "more", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(more), 0, 0},

    /* result reply */
    {RP(PROTO_OP_RESULT), "result", MT_RESULT, M_REQUIRED | M_OPEN, "", 0, 0, 0, 0, M(result_json), 0},
    {RP(PROTO_OP_RESULT), "result.n_total", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(result.n_total), 0, 0},
    {RP(PROTO_OP_RESULT), "result.n_largest", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(result.n_largest), 0,
     0},
    {RP(PROTO_OP_RESULT), "result.f_gro", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, M(result.f_gro), 0,
     0},
    {RP(PROTO_OP_RESULT), "result.outcome", MT_CHOICE, M_REQUIRED, "", 0, 0, 0, M(result.outcome), 0, CH_OUTCOME},
    {RP(PROTO_OP_RESULT), "result.n_fragments", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(result.n_fragments),
     0, 0},
    {RP(PROTO_OP_RESULT), "result.fragments", MT_INTS, M_REQUIRED, "", 0, 1e8, 0, M(result.fragments),
     M(result.n_fragment_sizes), 0},
    {RP(PROTO_OP_RESULT), "result.steps", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(result.steps), 0, 0},
    {RP(PROTO_OP_RESULT), "result.time", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, M(result.time), 0, 0},
    {RP(PROTO_OP_RESULT), "result.wall_seconds", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, M(result.wall_seconds), 0, 0},
    {RP(PROTO_OP_RESULT), "result.energy", MT_OBJECT, M_REQUIRED | M_OPEN, "", 0, 0, 0, 0, 0, 0},
    {RP(PROTO_OP_RESULT), "result.energy.drift", MT_NUMBER, M_REQUIRED, "J", -BIG, BIG, 0, M(result.energy_drift), 0,
     0},
    {RP(PROTO_OP_RESULT), "result.energy.initial", MT_ENERGY, 0, "J", 0, 0, 0, M(result.energy_initial), 0,
     0},
    {RP(PROTO_OP_RESULT), "result.energy.final", MT_ENERGY, 0, "J", 0, 0, 0, M(result.energy_final), 0, 0},
    {RP(PROTO_OP_RESULT), "result.scene", MT_SCENE, M_REQUIRED, "", 0, 0, 0, M(result.scene), 0, 0},

    /* campaigns: submit */
    {RQ(CS) | RP(CST), "definition", MT_CAMPAIGN, M_REQUIRED, "", 0, 0, 0, M(definition), M(definition_json), 0},
    {RP(CS) | RQ(CST) | RP(CST) | RQ(CC) | RP(CC), "campaign", MT_STRING, M_REQUIRED, "", 1,
     PROTO_CAMPAIGN_NAME_MAX, 0, M(campaign), 0, SC_ID},
    {RP(CS) | RP(CC), "runs", MT_INT, M_REQUIRED, "", 1, PROTO_MAX_CAMPAIGN_RUNS, 0, M(n_campaign_runs), 0, 0},

    /* campaigns: status reply */
    {RP(CST), "submitted", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, M(submitted), 0, 0},
    {RP(CST), "workers", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(workers), 0, 0},
    {RP(CST), "eta_s", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, M(eta_s), 0, 0},
    {RP(CST), "remaining_s", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, M(remaining_s), 0, 0},
    {RP(CST), "cost_per_particle_step", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0,
     M(cost_per_particle_step), 0, 0},
    {RP(CST), "calibrated_on", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, M(calibrated_on), 0, 0},
    {RP(CST), "runs", MT_OBJECTS, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, M(runs), M(n_runs), EL_RUN},
    {RP(CST), "runs[].job", MT_STRING, M_REQUIRED, "", 1, PROTO_JOB_ID_MAX, 0, R(job), 0, SC_ID},
    {RP(CST), "runs[].point", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, R(point), 0, 0},
    {RP(CST), "runs[].run", MT_INT, M_REQUIRED, "", 1, PROTO_MAX_CAMPAIGN_RUNS, 0, R(run), 0, 0},
    {RP(CST), "runs[].state", MT_CHOICE, M_REQUIRED, "", 0, 0, 0, R(state), 0, CH_STATE},
    {RP(CST), "runs[].n_particles", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, R(n_particles), 0, 0},
    {RP(CST), "runs[].step", MT_INT, M_REQUIRED, "", 0, UINT_MAX_JSON, 0, R(step), 0, 0},
    {RP(CST), "runs[].max_steps", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, R(max_steps), 0, 0},
    {RP(CST), "runs[].n_largest", MT_INT, M_REQUIRED | M_NULLABLE, "", 0, UINT_MAX_JSON, 0, R(n_largest), 0, 0},
    {RP(CST), "runs[].f_gro", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, R(f_gro), 0, 0},
    {RP(CST), "runs[].outcome", MT_STRING, 0, "", 0, PROTO_OUTCOME_MAX, 0, R(outcome), 0, SC_ASCII},
    {RP(CST), "runs[].wall_seconds", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, R(wall_seconds), 0, 0},
    {RP(CST), "runs[].predicted_s", MT_NUMBER, M_REQUIRED | M_NULLABLE, "s", 0, BIG, 0, R(predicted_s), 0, 0},
    {RP(CST), "runs[].x", MT_NUMBER, M_NULLABLE, "", -BIG, BIG, 0, R(x), 0, 0},
    /* a threshold search: its groups (sent only for one) */
    {RP(CST), "groups", MT_OBJECTS, 0, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, M(groups), M(n_groups), EL_GROUP},
    {RP(CST), "groups[].point", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, G(point), 0, 0},
    {RP(CST), "groups[].runs", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, G(runs), 0, 0},
    {RP(CST), "groups[].finished", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, G(finished), 0, 0},
    {RP(CST), "groups[].successes", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, G(successes), 0, 0},
    {RP(CST), "groups[].failures", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, G(failures), 0, 0},
    {RP(CST), "groups[].x_c", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, G(x_c), 0, 0},
    {RP(CST), "groups[].x_sd", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", 0, BIG, 0, G(x_sd), 0, 0},
    {RP(CST), "groups[].ci68_lo", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, G(ci68_lo), 0, 0},
    {RP(CST), "groups[].ci68_hi", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, G(ci68_hi), 0, 0},
    {RP(CST), "groups[].ci95_lo", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, G(ci95_lo), 0, 0},
    {RP(CST), "groups[].ci95_hi", MT_NUMBER, M_REQUIRED | M_NULLABLE, "", -BIG, BIG, 0, G(ci95_hi), 0, 0},
    {RP(CST), "groups[].phase", MT_STRING, M_REQUIRED, "", 1, PROTO_SEARCH_PHASE_MAX, 0, G(phase), 0, SC_ASCII},
    {RP(CST), "groups[].stopped", MT_BOOL, M_REQUIRED, "", 0, 0, 0, G(stopped), 0, 0},
    {RP(CST), "groups[].done", MT_BOOL, M_REQUIRED, "", 0, 0, 0, G(done), 0, 0},

    /* campaigns: list reply */
    {RP(CL), "campaigns", MT_OBJECTS, M_REQUIRED, "", 0, PROTO_MAX_JOBS, 0, M(campaigns), M(n_campaigns), EL_CAMPAIGN},
    {RP(CL), "campaigns[].campaign", MT_STRING, M_REQUIRED, "", 1, PROTO_CAMPAIGN_NAME_MAX, 0, S(campaign), 0, SC_ID},
    {RP(CL), "campaigns[].state", MT_CHOICE, M_REQUIRED, "", 0, 0, 0, S(state), 0, CH_STATE},
    {RP(CL), "campaigns[].submitted", MT_NUMBER, M_REQUIRED, "s", 0, BIG, 0, S(submitted), 0, 0},
    {RP(CL), "campaigns[].runs", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, S(runs), 0, 0},
    {RP(CL), "campaigns[].queued", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, S(queued), 0, 0},
    {RP(CL), "campaigns[].running", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, S(running), 0, 0},
    {RP(CL), "campaigns[].done", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, S(done), 0, 0},
    {RP(CL), "campaigns[].failed", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, S(failed), 0, 0},
    {RP(CL), "campaigns[].cancelled", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, S(cancelled), 0, 0},

    /* campaigns: cancel reply */
    {RP(CC), "cancelled", MT_INT, M_REQUIRED, "", 0, PROTO_MAX_CAMPAIGN_RUNS, 0, M(cancelled), 0, 0},

    /* error reply */
    {RP(PROTO_OP_ERROR), "error", MT_OBJECT, M_REQUIRED, "", 0, 0, 0, 0, 0, 0},
    {RP(PROTO_OP_ERROR), "error.code", MT_CHOICE, M_REQUIRED, "", 0, 0, 0, M(code), 0, CH_CODE},
    {RP(PROTO_OP_ERROR), "error.message", MT_STRING, M_REQUIRED, "", 0, PROTO_TEXT_MAX, 0, M(message), 0, SC_TEXT},
};

#define N_ROWS (sizeof rows / sizeof rows[0])

/* ---------------------------------------------------------------- names */

static const char *const op_names[PROTO_OP_COUNT] = {"ping", "submit", "status", "result", "cancel", "list",
                                                     "campaign_submit", "campaign_status", "campaign_list",
                                                     "campaign_cancel", "error"};
static const char *const state_names[PROTO_STATE_COUNT] = {"queued", "running", "done", "failed", "cancelled"};
static const char *const code_names[PROTO_E_COUNT] = {
    "bad_request", "unsupported_version", "unknown_op",    "not_found",     "conflict",
    "not_finished", "limit",             "invalid_scene", "shutting_down", "internal"};
static const char *const outcome_names[3] = {"sticking", "bouncing", "fragmentation"};

const char *proto_op_name(proto_op op)
{
    return (unsigned)op < PROTO_OP_COUNT ? op_names[op] : "unknown";
}

const char *proto_program_version(void)
{
    return DUST_VERSION;
}

const char *proto_outcome_name(dust_outcome o)
{
    return (unsigned)o < sizeof outcome_names / sizeof outcome_names[0] ? outcome_names[o] : "unknown";
}

const char *proto_state_name(proto_job_state s)
{
    return (unsigned)s < PROTO_STATE_COUNT ? state_names[s] : "unknown";
}

const char *proto_error_name(proto_error_code c)
{
    return (unsigned)c < PROTO_E_COUNT ? code_names[c] : "internal";
}

bool proto_state_parse(const char *name, proto_job_state *out)
{
    for (int i = 0; i < PROTO_STATE_COUNT; i++)
        if (strcmp(name, state_names[i]) == 0) {
            *out = (proto_job_state)i;
            return true;
        }
    return false;
}

bool proto_state_final(proto_job_state s)
{
    return s == PROTO_STATE_DONE || s == PROTO_STATE_FAILED || s == PROTO_STATE_CANCELLED;
}

const char *proto_strerror(proto_status st)
{
    switch (st) {
    case PROTO_OK:
        return "ok";
    case PROTO_EBADMSG:
        return "malformed or invalid message";
    case PROTO_EVERSION:
        return "unsupported protocol version";
    case PROTO_EUNKNOWN_OP:
        return "unknown op";
    case PROTO_ETOOBIG:
        return "message too large";
    case PROTO_ENOMEM:
        return "out of memory";
    }
    return "unknown status";
}

proto_error_code proto_status_code(proto_status st)
{
    switch (st) {
    case PROTO_EVERSION:
        return PROTO_E_VERSION;
    case PROTO_EUNKNOWN_OP:
        return PROTO_E_UNKNOWN_OP;
    case PROTO_ETOOBIG:
        return PROTO_E_LIMIT;
    case PROTO_ENOMEM:
        return PROTO_E_INTERNAL;
    default:
        return PROTO_E_BAD_REQUEST;
    }
}

static int choice_count(choice_id id)
{
    switch (id) {
    case CH_OP:
        return PROTO_OP_COUNT;
    case CH_STATE:
        return PROTO_STATE_COUNT;
    case CH_CODE:
        return PROTO_E_COUNT;
    case CH_OUTCOME:
        return 3;
    case CH_NONE:
        break;
    }
    return 0;
}

static const char *choice_name(choice_id id, int i)
{
    switch (id) {
    case CH_OP:
        return op_names[i];
    case CH_STATE:
        return state_names[i];
    case CH_CODE:
        return code_names[i];
    case CH_OUTCOME:
        return outcome_names[i];
    case CH_NONE:
        break;
    }
    return "";
}

/* The enum members a choice row points at have their own types; each is
 * read and written through its type. */
static void choice_store(choice_id id, void *at, int v)
{
    switch (id) {
    case CH_OP:
        *(proto_op *)at = (proto_op)v;
        break;
    case CH_STATE:
        *(proto_job_state *)at = (proto_job_state)v;
        break;
    case CH_CODE:
        *(proto_error_code *)at = (proto_error_code)v;
        break;
    case CH_OUTCOME:
        *(dust_outcome *)at = (dust_outcome)v;
        break;
    case CH_NONE:
        break;
    }
}

static int choice_load(choice_id id, const void *at)
{
    switch (id) {
    case CH_OP:
        return (int)*(const proto_op *)at;
    case CH_STATE:
        return (int)*(const proto_job_state *)at;
    case CH_CODE:
        return (int)*(const proto_error_code *)at;
    case CH_OUTCOME:
        return (int)*(const dust_outcome *)at;
    case CH_NONE:
        break;
    }
    return -1;
}

/* ----------------------------------------------------------- row lookup */

static unsigned kind_bit(proto_op op, bool reply)
{
    return reply ? RP(op) : RQ(op);
}

static const char *row_key(const mrow *f)
{
    const char *dot = strrchr(f->path, '.');
    return dot ? dot + 1 : f->path;
}

/* Whether the row's parent path is `parent` ("" for top level). */
static bool row_under(const mrow *f, const char *parent)
{
    size_t plen = (size_t)(row_key(f) - f->path);
    size_t want = strlen(parent);
    if (want == 0)
        return plen == 0;
    return plen == want + 1 && memcmp(f->path, parent, want) == 0;
}

static const mrow *find_row(unsigned kind, const char *parent, const char *key)
{
    for (size_t i = 0; i < N_ROWS; i++)
        if ((rows[i].msgs & kind) && row_under(&rows[i], parent) && strcmp(row_key(&rows[i]), key) == 0)
            return &rows[i];
    return NULL;
}

/* The row of an array element path ("jobs[]" -> the "jobs" row) or of an
 * object path; NULL for the top level. */
static const mrow *row_of_path(unsigned kind, const char *path)
{
    size_t n = strlen(path);
    if (n == 0)
        return NULL;
    for (size_t i = 0; i < N_ROWS; i++) {
        if (!(rows[i].msgs & kind))
            continue;
        size_t pn = strlen(rows[i].path);
        if (pn == n && memcmp(rows[i].path, path, n) == 0)
            return &rows[i];
        if (pn + 2 == n && memcmp(rows[i].path, path, pn) == 0 && strcmp(path + pn, "[]") == 0)
            return &rows[i];
    }
    return NULL;
}

/* ------------------------------------------------------------- defaults */

static void init_rows(unsigned kind, const char *parent_prefix, void *base)
{
    size_t plen = strlen(parent_prefix);
    for (size_t i = 0; i < N_ROWS; i++) {
        const mrow *f = &rows[i];
        if (!(f->msgs & kind))
            continue;
        bool under = plen == 0 ? strstr(f->path, "[]") == NULL
                               : strncmp(f->path, parent_prefix, plen) == 0 && f->path[plen] == '.';
        if (!under)
            continue;
        char *at = (char *)base + f->off;
        if (f->type == MT_INT) {
            int64_t v = (f->flags & M_NULLABLE) ? PROTO_NONE : (int64_t)f->dflt;
            memcpy(at, &v, sizeof v);
        } else if (f->type == MT_NUMBER) {
            double v = (f->flags & M_NULLABLE) ? NAN : f->dflt;
            memcpy(at, &v, sizeof v);
        } else if (f->type == MT_SCENE) {
            dust_scene sc = dust_scene_default();
            memcpy(at, &sc, sizeof sc);
        }
    }
}

void proto_job_status_init(proto_job_status *s)
{
    memset(s, 0, sizeof *s);
    init_rows(JOBS_RP, "jobs[]", s);
    s->state = PROTO_STATE_QUEUED;
}

void proto_run_status_init(proto_run_status *r)
{
    memset(r, 0, sizeof *r);
    init_rows(RP(CST), "runs[]", r);
    r->state = PROTO_STATE_QUEUED;
}

void proto_search_group_init(proto_search_group *g)
{
    memset(g, 0, sizeof *g);
    init_rows(RP(CST), "groups[]", g);
}

void proto_campaign_summary_init(proto_campaign_summary *s)
{
    memset(s, 0, sizeof *s);
    init_rows(RP(CL), "campaigns[]", s);
    s->state = PROTO_STATE_QUEUED;
}

static size_t elem_size(elem_id id)
{
    switch (id) {
    case EL_JOB:
        return sizeof(proto_job_status);
    case EL_RUN:
        return sizeof(proto_run_status);
    case EL_CAMPAIGN:
        return sizeof(proto_campaign_summary);
    case EL_GROUP:
        return sizeof(proto_search_group);
    }
    return 1;
}

static void elem_init(elem_id id, void *el)
{
    switch (id) {
    case EL_JOB:
        proto_job_status_init(el);
        break;
    case EL_RUN:
        proto_run_status_init(el);
        break;
    case EL_CAMPAIGN:
        proto_campaign_summary_init(el);
        break;
    case EL_GROUP:
        proto_search_group_init(el);
        break;
    }
}

void proto_msg_init(proto_msg *m, proto_op op, bool reply)
{
    memset(m, 0, sizeof *m);
    m->op = op;
    m->reply = reply;
    init_rows(kind_bit(op, reply), "", m);
    m->v = PROTO_VERSION;
    m->ok = reply && op != PROTO_OP_ERROR;
    m->protocol = PROTO_VERSION;
}

void proto_msg_free(proto_msg *m)
{
    if (m == NULL)
        return;
    free(m->jobs);
    m->jobs = NULL;
    free(m->scene_json);
    m->scene_json = NULL;
    m->n_jobs = 0;
    free(m->result_json);
    m->result_json = NULL;
    free(m->diagnostics_csv);
    m->diagnostics_csv = NULL;
    free(m->definition_json);
    m->definition_json = NULL;
    proto_campaign_destroy(&m->definition);
    free(m->runs);
    m->runs = NULL;
    m->n_runs = 0;
    free(m->groups);
    m->groups = NULL;
    m->n_groups = 0;
    free(m->campaigns);
    m->campaigns = NULL;
    m->n_campaigns = 0;
    free(m->result.fragments);
    m->result.fragments = NULL;
    m->result.n_fragment_sizes = 0;
}

/* Printable ASCII only: messages may quote user input, and an error reply
 * must always encode. */
static void sanitize_ascii(char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || (unsigned char)*s >= 0x7f)
            *s = '?';
}

void proto_msg_error(proto_msg *m, proto_error_code code, const char *fmt, ...)
{
    char req[PROTO_REQ_ID_MAX + 1];
    memcpy(req, m->req, sizeof req);
    proto_msg_free(m);
    proto_msg_init(m, PROTO_OP_ERROR, true);
    memcpy(m->req, req, sizeof req);
    m->code = (unsigned)code < PROTO_E_COUNT ? code : PROTO_E_INTERNAL;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m->message, sizeof m->message, fmt, ap);
    va_end(ap);
    sanitize_ascii(m->message);
}

/* ---------------------------------------------------------------- checks */

typedef struct ctx {
    unsigned kind;
    const char *label; /* "submit" or "submit reply": prefix of messages */
    char *err;
    size_t errlen;
    bool ignore_unknown; /* decoding a reply: keys without a row are skipped */
} ctx;

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

static proto_status fail(const ctx *c, proto_status st, const char *fmt, ...) PRINTF_LIKE(3, 4);
static proto_status fail(const ctx *c, proto_status st, const char *fmt, ...)
{
    if (c->err != NULL && c->errlen > 0) {
        int n = snprintf(c->err, c->errlen, "%s%s", c->label, c->label[0] ? ": " : "");
        if (n >= 0 && (size_t)n < c->errlen) {
            va_list ap;
            va_start(ap, fmt);
            vsnprintf(c->err + n, c->errlen - (size_t)n, fmt, ap);
            va_end(ap);
        }
    }
    return st;
}

static const char *num_text(char *buf, size_t cap, double v)
{
    if (v >= BIG)
        return "inf";
    if (v <= -BIG)
        return "-inf";
    return proto_json_format_double(buf, cap, v);
}

/* Well-formed UTF-8 (no overlongs, surrogates or code points past U+10FFFF). */
static bool utf8_valid(const unsigned char *s)
{
    while (*s) {
        unsigned c = *s;
        int n;
        unsigned cp;
        if (c < 0x80) {
            s++;
            continue;
        } else if ((c & 0xe0) == 0xc0) {
            n = 1;
            cp = c & 0x1f;
        } else if ((c & 0xf0) == 0xe0) {
            n = 2;
            cp = c & 0x0f;
        } else if ((c & 0xf8) == 0xf0) {
            n = 3;
            cp = c & 0x07;
        } else {
            return false;
        }
        for (int i = 1; i <= n; i++) {
            if ((s[i] & 0xc0) != 0x80)
                return false;
            cp = (cp << 6) | (s[i] & 0x3f);
        }
        static const unsigned min_cp[4] = {0, 0x80, 0x800, 0x10000};
        if (cp < min_cp[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
            return false;
        s += n + 1;
    }
    return true;
}

static bool id_char(char ch, bool first)
{
    bool alnum = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9');
    return alnum || (!first && (ch == '_' || ch == '-'));
}

/* Why s is not of class k, or NULL when it is. */
static const char *class_problem(sclass k, const char *s)
{
    switch (k) {
    case SC_ID:
        for (size_t i = 0; s[i]; i++)
            if (!id_char(s[i], i == 0))
                return i == 0 ? "must start with a letter or digit" : "may hold only letters, digits, '_' and '-'";
        return NULL;
    case SC_ASCII:
        for (size_t i = 0; s[i]; i++)
            if ((unsigned char)s[i] < 0x20 || (unsigned char)s[i] >= 0x7f)
                return "may hold only printable ASCII characters";
        return NULL;
    case SC_TEXT:
        for (size_t i = 0; s[i]; i++)
            if ((unsigned char)s[i] < 0x20 || s[i] == 0x7f)
                return "may not hold control characters";
        return utf8_valid((const unsigned char *)s) ? NULL : "is not valid UTF-8";
    }
    return NULL;
}

bool proto_job_id_valid(const char *s, char *err, size_t errlen)
{
    size_t n = strlen(s);
    const char *why = NULL;
    if (n == 0)
        why = "is empty";
    else if (n > PROTO_JOB_ID_MAX)
        why = "is longer than 64 bytes";
    else
        why = class_problem(SC_ID, s);
    if (why != NULL && err != NULL && errlen > 0) {
        char q[48];
        snprintf(err, errlen, "job id '%s' %s", proto_json_quote(q, sizeof q, s), why);
    }
    return why == NULL;
}

static proto_status check_string(const ctx *c, const mrow *f, const char *where, const char *s)
{
    size_t n = strlen(s);
    char q[48];
    if ((double)n < f->min || (double)n > f->max)
        return fail(c, PROTO_EBADMSG, "%s must be %.0f to %.0f bytes long, got %zu", where, f->min, f->max, n);
    const char *why = class_problem((sclass)f->kind, s);
    if (why != NULL)
        return fail(c, PROTO_EBADMSG, "%s %s, got '%s'", where, why, proto_json_quote(q, sizeof q, s));
    return PROTO_OK;
}

static proto_status check_int(const ctx *c, const mrow *f, const char *where, double d)
{
    char a[40], b[40], v[40];
    if (!isfinite(d) || d != floor(d) || fabs(d) > PROTO_MAX_INT || d < f->min || d > f->max)
        return fail(c, PROTO_EBADMSG, "%s must be an integer in [%s, %s], got %s", where,
                    num_text(a, sizeof a, f->min), num_text(b, sizeof b, f->max), num_text(v, sizeof v, d));
    return PROTO_OK;
}

static proto_status check_number(const ctx *c, const mrow *f, const char *where, double d)
{
    char a[40], b[40], v[40];
    if (!isfinite(d))
        return fail(c, PROTO_EBADMSG, "%s must be a finite number, got %s", where, num_text(v, sizeof v, d));
    if (d < f->min || d > f->max)
        return fail(c, PROTO_EBADMSG, "%s must be in [%s, %s]%s%s, got %s", where, num_text(a, sizeof a, f->min),
                    num_text(b, sizeof b, f->max), f->unit[0] ? " " : "", f->unit, num_text(v, sizeof v, d));
    return PROTO_OK;
}

/* ---------------------------------------------------------------- decode */

static proto_status walk(const ctx *c, const cJSON *obj, const char *tpath, const char *dpath, void *base);

/* Parses scene text; messages of proto_scene_parse name fields from
 * "scene", so they are prefixed with where the scene is ("result."). */
static proto_status parse_scene_text(const ctx *c, const char *where, const char *text, dust_scene *out)
{
    char msg[PROTO_TEXT_MAX];
    dust_status st = proto_scene_parse(text, strlen(text), out, msg, sizeof msg);
    if (st == DUST_ENOMEM)
        return fail(c, PROTO_ENOMEM, "out of memory reading %s", where);
    if (st != DUST_OK) {
        size_t wl = strlen(where);
        size_t prefix = wl >= 5 ? wl - 5 : 0;
        return fail(c, PROTO_EBADMSG, "%.*s%s", (int)prefix, where, msg);
    }
    return PROTO_OK;
}

static proto_status decode_scene(const ctx *c, const mrow *f, const char *where, const cJSON *v, void *base)
{
    if (!cJSON_IsObject(v))
        return fail(c, PROTO_EBADMSG, "%s must be an object, got %s", where, proto_json_type_name(v));
    char *text = proto_json_exact_text(v, false);
    if (text == NULL)
        return fail(c, PROTO_ENOMEM, "out of memory reading %s", where);
    proto_status st = parse_scene_text(c, where, text, (dust_scene *)(void *)((char *)base + f->off));
    if (st != PROTO_OK || !(f->flags & M_TEXT)) {
        free(text);
        return st;
    }
    char *old;
    memcpy(&old, (char *)base + f->aux, sizeof old);
    free(old);
    memcpy((char *)base + f->aux, &text, sizeof text);
    return PROTO_OK;
}

/* Parses campaign text; its messages name fields from "campaign". */
static proto_status parse_campaign_text(const ctx *c, const char *where, const char *text, proto_campaign **out)
{
    char msg[PROTO_TEXT_MAX];
    dust_status st = proto_campaign_parse(text, strlen(text), out, msg, sizeof msg);
    if (st == DUST_ENOMEM)
        return fail(c, PROTO_ENOMEM, "out of memory reading %s", where);
    if (st != DUST_OK)
        return fail(c, PROTO_EBADMSG, "%s: %s", where, msg);
    return PROTO_OK;
}

static proto_status decode_campaign(const ctx *c, const mrow *f, const char *where, const cJSON *v, void *base)
{
    if (!cJSON_IsObject(v))
        return fail(c, PROTO_EBADMSG, "%s must be an object (a campaign file), got %s", where, proto_json_type_name(v));
    char *text = proto_json_exact_text(v, false);
    if (text == NULL)
        return fail(c, PROTO_ENOMEM, "out of memory reading %s", where);
    proto_campaign *def = NULL;
    proto_status st = parse_campaign_text(c, where, text, &def);
    if (st != PROTO_OK) {
        free(text);
        return st;
    }
    char *old_text;
    proto_campaign *old;
    memcpy(&old_text, (char *)base + f->aux, sizeof old_text);
    memcpy(&old, (char *)base + f->off, sizeof old);
    free(old_text);
    proto_campaign_destroy(&old);
    memcpy((char *)base + f->aux, &text, sizeof text);
    memcpy((char *)base + f->off, &def, sizeof def);
    return PROTO_OK;
}

static proto_status apply(const ctx *c, const mrow *f, const cJSON *v, const char *dpath, void *base)
{
    char *at = (char *)base + f->off;
    switch (f->type) {
    case MT_OBJECT:
        if (!cJSON_IsObject(v))
            return fail(c, PROTO_EBADMSG, "%s must be an object, got %s", dpath, proto_json_type_name(v));
        return walk(c, v, f->path, dpath, base);

    case MT_STRING: {
        if (!cJSON_IsString(v) || v->valuestring == NULL)
            return fail(c, PROTO_EBADMSG, "%s must be a string, got %s", dpath, proto_json_type_name(v));
        proto_status st = check_string(c, f, dpath, v->valuestring);
        if (st != PROTO_OK)
            return st;
        memcpy(at, v->valuestring, strlen(v->valuestring) + 1);
        return PROTO_OK;
    }

    case MT_CHOICE: {
        choice_id id = (choice_id)f->kind;
        char list[200] = "", q[48];
        size_t n = 0;
        for (int i = 0; i < choice_count(id) && n < sizeof list; i++) {
            int w = snprintf(list + n, sizeof list - n, "%s%s", i ? ", " : "", choice_name(id, i));
            n += w > 0 ? (size_t)w : 0;
        }
        if (!cJSON_IsString(v) || v->valuestring == NULL)
            return fail(c, PROTO_EBADMSG, "%s must be one of %s, got %s", dpath, list, proto_json_type_name(v));
        for (int i = 0; i < choice_count(id); i++)
            if (strcmp(v->valuestring, choice_name(id, i)) == 0) {
                choice_store(id, at, i);
                return PROTO_OK;
            }
        return fail(c, PROTO_EBADMSG, "%s must be one of %s, got '%s'", dpath, list,
                    proto_json_quote(q, sizeof q, v->valuestring));
    }

    case MT_STATES: {
        int n = cJSON_IsArray(v) ? cJSON_GetArraySize(v) : -1;
        if (n < (int)f->min || n > (int)f->max)
            return fail(c, PROTO_EBADMSG, "%s must be an array of 1 to %d state names, got %s", dpath,
                        (int)f->max, cJSON_IsArray(v) ? "an array of another length" : proto_json_type_name(v));
        unsigned mask = 0;
        int i = 0;
        for (const cJSON *e = v->child; e != NULL; e = e->next, i++) {
            proto_job_state s;
            char q[48];
            if (!cJSON_IsString(e) || e->valuestring == NULL)
                return fail(c, PROTO_EBADMSG, "%s[%d] must be a state name, got %s", dpath, i, proto_json_type_name(e));
            if (!proto_state_parse(e->valuestring, &s))
                return fail(c, PROTO_EBADMSG,
                            "%s[%d] must be one of queued, running, done, failed, cancelled, got '%s'", dpath, i,
                            proto_json_quote(q, sizeof q, e->valuestring));
            mask |= 1u << s;
        }
        memcpy(at, &mask, sizeof mask);
        return PROTO_OK;
    }

    case MT_INT: {
        int64_t iv = PROTO_NONE;
        if (cJSON_IsNull(v) && (f->flags & M_NULLABLE)) {
            memcpy(at, &iv, sizeof iv);
            return PROTO_OK;
        }
        if (!cJSON_IsNumber(v))
            return fail(c, PROTO_EBADMSG, "%s must be an integer%s, got %s", dpath,
                        (f->flags & M_NULLABLE) ? " or null" : "", proto_json_type_name(v));
        proto_status st = check_int(c, f, dpath, v->valuedouble); /* never valueint: it saturates */
        if (st != PROTO_OK)
            return st;
        iv = (int64_t)v->valuedouble;
        memcpy(at, &iv, sizeof iv);
        return PROTO_OK;
    }

    case MT_NUMBER: {
        double d = NAN;
        if (cJSON_IsNull(v) && (f->flags & M_NULLABLE)) {
            memcpy(at, &d, sizeof d);
            return PROTO_OK;
        }
        if (!cJSON_IsNumber(v))
            return fail(c, PROTO_EBADMSG, "%s must be a number%s%s%s, got %s", dpath, f->unit[0] ? " in " : "",
                        f->unit, (f->flags & M_NULLABLE) ? " or null" : "", proto_json_type_name(v));
        proto_status st = check_number(c, f, dpath, v->valuedouble);
        if (st != PROTO_OK)
            return st;
        d = v->valuedouble;
        memcpy(at, &d, sizeof d);
        return PROTO_OK;
    }

    case MT_BOOL: {
        if (!cJSON_IsBool(v))
            return fail(c, PROTO_EBADMSG, "%s must be true or false, got %s", dpath, proto_json_type_name(v));
        bool b = cJSON_IsTrue(v) != 0;
        memcpy(at, &b, sizeof b);
        return PROTO_OK;
    }

    case MT_BLOB: {
        if (!cJSON_IsString(v) || v->valuestring == NULL)
            return fail(c, PROTO_EBADMSG, "%s must be a string, got %s", dpath, proto_json_type_name(v));
        size_t len = strlen(v->valuestring);
        if ((double)len > f->max)
            return fail(c, PROTO_EBADMSG, "%s is %zu bytes, more than %.0f", dpath, len, f->max);
        char *text = malloc(len + 1);
        if (text == NULL)
            return fail(c, PROTO_ENOMEM, "out of memory reading %s", dpath);
        memcpy(text, v->valuestring, len + 1);
        char *old;
        memcpy(&old, at, sizeof old);
        free(old);
        memcpy(at, &text, sizeof text);
        return PROTO_OK;
    }

    case MT_INTS: {
        if (!cJSON_IsArray(v))
            return fail(c, PROTO_EBADMSG, "%s must be an array of integers, got %s", dpath, proto_json_type_name(v));
        int n = cJSON_GetArraySize(v);
        if ((double)n > f->max)
            return fail(c, PROTO_EBADMSG, "%s has %d entries, more than %.0f", dpath, n, f->max);
        int64_t *arr = malloc(((size_t)n + 1) * sizeof *arr);
        if (arr == NULL)
            return fail(c, PROTO_ENOMEM, "out of memory reading %s", dpath);
        mrow elem = *f;
        elem.min = 1;
        elem.max = PROTO_MAX_INT;
        int i = 0;
        for (const cJSON *e = v->child; e != NULL; e = e->next, i++) {
            char w[200];
            snprintf(w, sizeof w, "%s[%d]", dpath, i);
            proto_status st = cJSON_IsNumber(e) ? check_int(c, &elem, w, e->valuedouble)
                                                : fail(c, PROTO_EBADMSG, "%s must be an integer, got %s", w,
                                                       proto_json_type_name(e));
            if (st != PROTO_OK) {
                free(arr);
                return st;
            }
            arr[i] = (int64_t)e->valuedouble;
        }
        int64_t *old;
        memcpy(&old, at, sizeof old);
        free(old);
        memcpy(at, &arr, sizeof arr);
        size_t count = (size_t)n;
        memcpy((char *)base + f->aux, &count, sizeof count);
        return PROTO_OK;
    }

    case MT_OBJECTS: {
        if (!cJSON_IsArray(v))
            return fail(c, PROTO_EBADMSG, "%s must be an array of objects, got %s", dpath, proto_json_type_name(v));
        int n = cJSON_GetArraySize(v);
        if ((double)n > f->max)
            return fail(c, PROTO_EBADMSG, "%s has %d entries, more than %.0f", dpath, n, f->max);
        size_t size = elem_size((elem_id)f->kind);
        char *arr = calloc((size_t)n + 1, size);
        if (arr == NULL)
            return fail(c, PROTO_ENOMEM, "out of memory reading %s", dpath);
        int i = 0;
        char tpath[64];
        snprintf(tpath, sizeof tpath, "%s[]", f->path);
        for (const cJSON *e = v->child; e != NULL; e = e->next, i++) {
            char w[200];
            snprintf(w, sizeof w, "%s[%d]", dpath, i);
            void *el = arr + (size_t)i * size;
            elem_init((elem_id)f->kind, el);
            proto_status st = cJSON_IsObject(e) ? walk(c, e, tpath, w, el)
                                                : fail(c, PROTO_EBADMSG, "%s must be an object, got %s", w,
                                                       proto_json_type_name(e));
            if (st != PROTO_OK) {
                free(arr);
                return st;
            }
        }
        void *old;
        memcpy(&old, at, sizeof old);
        free(old);
        memcpy(at, &arr, sizeof arr);
        size_t count = (size_t)n;
        memcpy((char *)base + f->aux, &count, sizeof count);
        return PROTO_OK;
    }

    case MT_CAMPAIGN:
        return decode_campaign(c, f, dpath, v, base);

    case MT_SCENE:
        return decode_scene(c, f, dpath, v, base);

    case MT_ENERGY: {
        char why[200];
        dust_energy e;
        if (!proto_energy_from_cjson(v, &e, why, sizeof why))
            return fail(c, PROTO_EBADMSG, "%s: %s", dpath, why);
        memcpy(at, &e, sizeof e);
        return PROTO_OK;
    }

    case MT_RESULT: {
        if (!cJSON_IsObject(v))
            return fail(c, PROTO_EBADMSG, "%s must be an object, got %s", dpath, proto_json_type_name(v));
        proto_status st = walk(c, v, f->path, dpath, base);
        if (st != PROTO_OK)
            return st;
        char *text = proto_json_exact_text(v, true);
        if (text == NULL)
            return fail(c, PROTO_ENOMEM, "out of memory reading %s", dpath);
        char *old;
        memcpy(&old, (char *)base + f->aux, sizeof old);
        free(old);
        memcpy((char *)base + f->aux, &text, sizeof text);
        return PROTO_OK;
    }
    }
    return fail(c, PROTO_EBADMSG, "%s: internal table error", dpath);
}

static proto_status unknown_key(const ctx *c, const char *tpath, const char *dpath, const char *key)
{
    char known[400] = "", q[48];
    size_t n = 0;
    for (size_t i = 0; i < N_ROWS && n < sizeof known; i++) {
        if (!(rows[i].msgs & c->kind) || !row_under(&rows[i], tpath))
            continue;
        int w = snprintf(known + n, sizeof known - n, "%s%s", n ? ", " : "", row_key(&rows[i]));
        n += w > 0 ? (size_t)w : 0;
    }
    return fail(c, PROTO_EBADMSG, "%s%sunknown key '%s' (known: %s)", dpath, dpath[0] ? ": " : "",
                proto_json_quote(q, sizeof q, key), known[0] ? known : "none");
}

static proto_status walk(const ctx *c, const cJSON *obj, const char *tpath, const char *dpath, void *base)
{
    bool seen[N_ROWS];
    memset(seen, 0, sizeof seen);
    const mrow *self = row_of_path(c->kind, tpath);
    bool open = self != NULL && (self->flags & M_OPEN);
    bool top = tpath[0] == '\0';

    for (const cJSON *m = obj->child; m != NULL; m = m->next) {
        const char *key = m->string != NULL ? m->string : "";
        const mrow *f = find_row(c->kind, tpath, key);
        if (f == NULL) {
            if (open || c->ignore_unknown)
                continue;
            return unknown_key(c, tpath, dpath, key);
        }
        size_t idx = (size_t)(f - rows);
        char where[160];
        snprintf(where, sizeof where, "%s%s%s", dpath, dpath[0] ? "." : "", key);
        if (seen[idx])
            return fail(c, PROTO_EBADMSG, "duplicate key '%s'", where);
        seen[idx] = true;
        if (top && (strcmp(f->path, "v") == 0 || strcmp(f->path, "op") == 0))
            continue; /* read first, in proto_decode */
        proto_status st = apply(c, f, m, where, base);
        if (st != PROTO_OK)
            return st;
    }
    for (size_t i = 0; i < N_ROWS; i++) {
        const mrow *f = &rows[i];
        if (!(f->flags & M_REQUIRED) || seen[i] || !(f->msgs & c->kind) || !row_under(f, tpath))
            continue;
        return fail(c, PROTO_EBADMSG, "%s%s%s is required", dpath, dpath[0] ? "." : "", row_key(f));
    }
    return PROTO_OK;
}

proto_status proto_decode(const void *buf, size_t len, bool reply, proto_msg *out, char *err, size_t errlen)
{
    proto_msg_init(out, PROTO_OP_PING, reply);
    ctx c = {ALL_RQ | ALL_RP, reply ? "reply" : "request", err, errlen, reply};
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    size_t limit = reply ? PROTO_MAX_REPLY : PROTO_MAX_REQUEST;
    if (buf == NULL || len == 0)
        return fail(&c, PROTO_EBADMSG, "empty message (expected a JSON object)");
    if (len > limit)
        return fail(&c, PROTO_ETOOBIG, "message is %zu bytes, more than the limit of %zu", len, limit);

    const char *text = buf;
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &end, 0);
    if (root == NULL) {
        size_t at = end != NULL && end >= text ? (size_t)(end - text) : 0;
        return fail(&c, PROTO_EBADMSG, "not valid JSON (error at byte %zu of %zu)", at, len);
    }
    proto_status st = PROTO_OK;
    for (size_t at = (size_t)(end - text); at < len && st == PROTO_OK; at++)
        if (text[at] != ' ' && text[at] != '\t' && text[at] != '\n' && text[at] != '\r')
            st = fail(&c, PROTO_EBADMSG, "trailing content after the JSON object (at byte %zu)", at);
    if (st == PROTO_OK && !cJSON_IsObject(root))
        st = fail(&c, PROTO_EBADMSG, "a message must be a JSON object, got %s", proto_json_type_name(root));
    if (st != PROTO_OK) {
        cJSON_Delete(root);
        return st;
    }

    /* The envelope first: the request id (to echo), the version, the op. */
    const cJSON *req = cJSON_GetObjectItemCaseSensitive(root, "req");
    if (cJSON_IsString(req) && req->valuestring != NULL && strlen(req->valuestring) <= PROTO_REQ_ID_MAX &&
        class_problem(SC_ASCII, req->valuestring) == NULL)
        memcpy(out->req, req->valuestring, strlen(req->valuestring) + 1);

    const cJSON *v = cJSON_GetObjectItemCaseSensitive(root, "v");
    const cJSON *op = cJSON_GetObjectItemCaseSensitive(root, "op");
    char q[48];
    if (v == NULL)
        st = fail(&c, PROTO_EVERSION, "v (the protocol version, %d) is required", PROTO_VERSION);
    else if (!cJSON_IsNumber(v) || v->valuedouble != (double)PROTO_VERSION)
        st = fail(&c, PROTO_EVERSION, "v must be %d (this side speaks protocol version %d), got %s", PROTO_VERSION,
                  PROTO_VERSION,
                  cJSON_IsNumber(v) ? num_text(q, sizeof q, v->valuedouble) : proto_json_type_name(v));
    else if (op == NULL)
        st = fail(&c, PROTO_EUNKNOWN_OP, "op is required");
    else if (!cJSON_IsString(op) || op->valuestring == NULL)
        st = fail(&c, PROTO_EUNKNOWN_OP, "op must be a string, got %s", proto_json_type_name(op));
    if (st != PROTO_OK) {
        cJSON_Delete(root);
        return st;
    }
    int opi = -1;
    for (int i = 0; i < PROTO_OP_COUNT; i++)
        if (strcmp(op->valuestring, op_names[i]) == 0)
            opi = i;
    if (opi < 0 || (!reply && opi == PROTO_OP_ERROR)) {
        char known[300] = "";
        size_t kn = 0;
        for (int i = 0; i < PROTO_OP_COUNT; i++)
            if (reply || i != PROTO_OP_ERROR) {
                int w = snprintf(known + kn, sizeof known - kn, "%s%s", kn ? ", " : "", op_names[i]);
                kn += w > 0 && (size_t)w < sizeof known - kn ? (size_t)w : 0;
            }
        st = fail(&c, PROTO_EUNKNOWN_OP, "op '%s' is not a %s (known: %s)", proto_json_quote(q, sizeof q, op->valuestring),
                  reply ? "reply" : "request", known);
        cJSON_Delete(root);
        return st;
    }
    char saved_req[PROTO_REQ_ID_MAX + 1];
    memcpy(saved_req, out->req, sizeof saved_req);
    proto_msg_init(out, (proto_op)opi, reply);
    memcpy(out->req, saved_req, sizeof saved_req);

    char label[40];
    snprintf(label, sizeof label, "%s%s", op_names[opi], reply ? " reply" : "");
    c.kind = kind_bit((proto_op)opi, reply);
    c.label = label;
    st = walk(&c, root, "", "", out);
    if (st == PROTO_OK && reply && out->ok != (opi != PROTO_OP_ERROR))
        st = fail(&c, PROTO_EBADMSG, "ok must be %s for op %s", opi != PROTO_OP_ERROR ? "true" : "false", label);
    cJSON_Delete(root);
    if (st != PROTO_OK) {
        proto_op keep = out->op;
        memcpy(saved_req, out->req, sizeof saved_req);
        proto_msg_free(out);
        proto_msg_init(out, keep, reply);
        memcpy(out->req, saved_req, sizeof saved_req);
    }
    return st;
}

/* ---------------------------------------------------------------- encode */

static proto_status emit(const ctx *c, cJSON *obj, const char *tpath, const char *dpath, const void *base);

static proto_status add(const ctx *c, cJSON *obj, const char *key, cJSON *item, const char *where)
{
    if (proto_json_add(obj, key, item) == NULL)
        return fail(c, PROTO_ENOMEM, "out of memory writing %s", where);
    return PROTO_OK;
}

static proto_status emit_row(const ctx *c, cJSON *obj, const mrow *f, const char *where, const void *base)
{
    const char *at = (const char *)base + f->off;
    const char *key = row_key(f);
    switch (f->type) {
    case MT_OBJECT: {
        cJSON *sub = cJSON_CreateObject();
        if (sub == NULL)
            return fail(c, PROTO_ENOMEM, "out of memory writing %s", where);
        proto_status st = emit(c, sub, f->path, where, base);
        if (st != PROTO_OK) {
            cJSON_Delete(sub);
            return st;
        }
        return add(c, obj, key, sub, where);
    }
    case MT_STRING: {
        const char *s = at;
        if (s[0] == '\0' && !(f->flags & M_REQUIRED))
            return PROTO_OK;
        if (memchr(s, '\0', (size_t)f->max + 1) == NULL)
            return fail(c, PROTO_EBADMSG, "%s is not terminated", where);
        proto_status st = check_string(c, f, where, s);
        return st != PROTO_OK ? st : add(c, obj, key, cJSON_CreateString(s), where);
    }
    case MT_CHOICE: {
        int v = choice_load((choice_id)f->kind, at);
        if (v < 0 || v >= choice_count((choice_id)f->kind))
            return fail(c, PROTO_EBADMSG, "%s has no name for value %d", where, v);
        return add(c, obj, key, cJSON_CreateString(choice_name((choice_id)f->kind, v)), where);
    }
    case MT_STATES: {
        unsigned mask;
        memcpy(&mask, at, sizeof mask);
        if (mask == 0)
            return PROTO_OK;
        if (mask >> PROTO_STATE_COUNT)
            return fail(c, PROTO_EBADMSG, "%s holds unknown states", where);
        cJSON *arr = cJSON_CreateArray();
        for (int i = 0; arr != NULL && i < PROTO_STATE_COUNT; i++)
            if ((mask & (1u << i)) && proto_json_append(arr, cJSON_CreateString(state_names[i])) == NULL) {
                cJSON_Delete(arr);
                arr = NULL;
            }
        return add(c, obj, key, arr, where);
    }
    case MT_INT: {
        int64_t v;
        memcpy(&v, at, sizeof v);
        if ((f->flags & M_NULLABLE) && v == PROTO_NONE)
            return (f->flags & M_REQUIRED) ? add(c, obj, key, cJSON_CreateNull(), where) : PROTO_OK;
        proto_status st = check_int(c, f, where, (double)v);
        return st != PROTO_OK ? st : add(c, obj, key, proto_json_int(v), where);
    }
    case MT_NUMBER: {
        double v;
        memcpy(&v, at, sizeof v);
        if ((f->flags & M_NULLABLE) && isnan(v))
            return (f->flags & M_REQUIRED) ? add(c, obj, key, cJSON_CreateNull(), where) : PROTO_OK;
        proto_status st = check_number(c, f, where, v);
        return st != PROTO_OK ? st : add(c, obj, key, proto_json_number(v), where);
    }
    case MT_BOOL: {
        bool b;
        memcpy(&b, at, sizeof b);
        if (!b && (f->flags & M_IF_TRUE))
            return PROTO_OK;
        return add(c, obj, key, cJSON_CreateBool(b), where);
    }
    case MT_BLOB: {
        const char *text;
        memcpy(&text, at, sizeof text);
        if (text == NULL)
            return PROTO_OK;
        if ((double)strlen(text) > f->max)
            return fail(c, PROTO_EBADMSG, "%s is longer than %.0f bytes", where, f->max);
        return add(c, obj, key, cJSON_CreateString(text), where);
    }
    case MT_INTS: {
        const int64_t *v;
        size_t n;
        memcpy(&v, at, sizeof v);
        memcpy(&n, (const char *)base + f->aux, sizeof n);
        if ((double)n > f->max || (n > 0 && v == NULL))
            return fail(c, PROTO_EBADMSG, "%s: bad array", where);
        cJSON *arr = cJSON_CreateArray();
        for (size_t i = 0; arr != NULL && i < n; i++)
            if (proto_json_append(arr, proto_json_int(v[i])) == NULL) {
                cJSON_Delete(arr);
                arr = NULL;
            }
        return add(c, obj, key, arr, where);
    }
    case MT_OBJECTS: {
        const char *v;
        size_t n, size = elem_size((elem_id)f->kind);
        memcpy(&v, at, sizeof v);
        memcpy(&n, (const char *)base + f->aux, sizeof n);
        if ((double)n > f->max)
            return fail(c, PROTO_EBADMSG, "%s has %zu entries, more than %.0f", where, n, f->max);
        if (n > 0 && v == NULL)
            return fail(c, PROTO_EBADMSG, "%s: missing array", where);
        if (n == 0 && !(f->flags & M_REQUIRED))
            return PROTO_OK; /* an optional array (groups) is sent only when it has entries */
        cJSON *arr = cJSON_CreateArray();
        if (arr == NULL)
            return fail(c, PROTO_ENOMEM, "out of memory writing %s", where);
        char tpath[64];
        snprintf(tpath, sizeof tpath, "%s[]", f->path);
        for (size_t i = 0; i < n; i++) {
            char w[200];
            snprintf(w, sizeof w, "%s[%zu]", where, i);
            cJSON *el = proto_json_append(arr, cJSON_CreateObject());
            proto_status st = el == NULL ? fail(c, PROTO_ENOMEM, "out of memory writing %s", w)
                                         : emit(c, el, tpath, w, v + i * size);
            if (st != PROTO_OK) {
                cJSON_Delete(arr);
                return st;
            }
        }
        return add(c, obj, key, arr, where);
    }
    case MT_CAMPAIGN: {
        const char *text = NULL;
        const proto_campaign *def = NULL;
        memcpy(&text, (const char *)base + f->aux, sizeof text);
        memcpy(&def, at, sizeof def);
        if (text == NULL && def != NULL)
            text = def->text;
        if (text == NULL)
            return fail(c, PROTO_EBADMSG, "%s is required", where);
        if (text != (def != NULL ? def->text : NULL)) {
            proto_campaign *check = NULL;
            proto_status st = parse_campaign_text(c, where, text, &check);
            proto_campaign_destroy(&check);
            if (st != PROTO_OK)
                return st;
        }
        return add(c, obj, key, cJSON_CreateRaw(text), where);
    }
    case MT_SCENE: {
        const char *text = NULL;
        if (f->flags & M_TEXT)
            memcpy(&text, (const char *)base + f->aux, sizeof text);
        if (text == NULL)
            return add(c, obj, key, proto_scene_to_json((const dust_scene *)(const void *)at), where);
        dust_scene check;
        proto_status st = parse_scene_text(c, where, text, &check);
        return st != PROTO_OK ? st : add(c, obj, key, cJSON_CreateRaw(text), where);
    }
    case MT_ENERGY: {
        dust_energy e;
        memcpy(&e, at, sizeof e);
        return add(c, obj, key, proto_energy_to_cjson(&e), where);
    }
    case MT_RESULT: {
        const char *text;
        memcpy(&text, (const char *)base + f->aux, sizeof text);
        if (text == NULL)
            return fail(c, PROTO_EBADMSG, "%s is required", where);
        return add(c, obj, key, cJSON_CreateRaw(text), where);
    }
    }
    return fail(c, PROTO_EBADMSG, "%s: internal table error", where);
}

static proto_status emit(const ctx *c, cJSON *obj, const char *tpath, const char *dpath, const void *base)
{
    for (size_t i = 0; i < N_ROWS; i++) {
        const mrow *f = &rows[i];
        if (!(f->msgs & c->kind) || !row_under(f, tpath))
            continue;
        char where[160];
        snprintf(where, sizeof where, "%s%s%s", dpath, dpath[0] ? "." : "", row_key(f));
        proto_status st = emit_row(c, obj, f, where, base);
        if (st != PROTO_OK)
            return st;
    }
    return PROTO_OK;
}

char *proto_encode(const proto_msg *m, size_t *len, char *err, size_t errlen)
{
    char label[40];
    snprintf(label, sizeof label, "%s%s", proto_op_name(m->op), m->reply ? " reply" : "");
    ctx c = {0, label, err, errlen, false};
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    if ((unsigned)m->op >= PROTO_OP_COUNT || (!m->reply && m->op == PROTO_OP_ERROR)) {
        fail(&c, PROTO_EBADMSG, "no such message");
        return NULL;
    }
    if (m->reply && m->ok != (m->op != PROTO_OP_ERROR)) {
        fail(&c, PROTO_EBADMSG, "ok must be %s", m->op != PROTO_OP_ERROR ? "true" : "false");
        return NULL;
    }
    c.kind = kind_bit(m->op, m->reply);
    cJSON *root = cJSON_CreateObject();
    if (root == NULL) {
        fail(&c, PROTO_ENOMEM, "out of memory");
        return NULL;
    }
    proto_status st = emit(&c, root, "", "", m);
    char *out = NULL;
    if (st == PROTO_OK) {
        char *t = cJSON_PrintUnformatted(root);
        if (t != NULL) {
            size_t n = strlen(t);
            out = malloc(n + 1);
            if (out != NULL) {
                memcpy(out, t, n + 1);
                if (len != NULL)
                    *len = n;
            }
            cJSON_free(t);
        }
        if (out == NULL)
            fail(&c, PROTO_ENOMEM, "out of memory");
    }
    cJSON_Delete(root);
    return out;
}

/* ----------------------------------------------------------------- list */

void proto_messages_each_field(void (*fn)(const char *messages, const char *path, void *arg), void *arg)
{
    for (size_t i = 0; i < N_ROWS; i++) {
        char names[400] = "";
        size_t n = 0;
        for (int op = 0; op < PROTO_OP_COUNT; op++)
            for (int r = 0; r < 2; r++)
                if (rows[i].msgs & kind_bit((proto_op)op, r != 0)) {
                    int w = snprintf(names + n, sizeof names - n, "%s%s %s", n ? ", " : "", op_names[op],
                                     r ? "reply" : "request");
                    n += w > 0 && (size_t)w < sizeof names - n ? (size_t)w : 0;
                }
        fn(names, rows[i].path, arg);
    }
}
