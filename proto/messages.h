/*
 * messages.h -- the client/daemon protocol: messages as C structs, a JSON
 * codec, and validation of every field (human description: PROTOCOL.md).
 *
 * A message is one ZeroMQ frame holding one JSON object.  Every message has
 * the envelope keys
 *     "v"   protocol version (PROTO_VERSION), an integer
 *     "op"  ping | submit | status | result | cancel | list |
 *           campaign_submit | campaign_status | campaign_list |
 *           campaign_cancel (requests), the same names or "error" (replies)
 *     "req" optional request id chosen by the client, echoed in the reply
 *     "ok"  replies only: true, or false for op "error"
 * and then the fields of its op.  Which fields exist, their JSON type, unit,
 * range, size limit and whether they are required is defined once, in the
 * field table of messages.c; the decoder, the encoder and the describer are
 * walks over that table, and PROTOCOL.md states the same table for people
 * (a test checks that it names every row).
 *
 * Decoding refuses, with a message naming the field ("submit.priority must
 * be an integer in [-100, 100], got 1000"): text that is not one JSON
 * object, a wrong or missing version or op, unknown and duplicate keys,
 * wrong types, numbers out of range or not finite, integers that are not
 * whole or not below 2^53, strings that are too long or hold characters
 * outside their class (job ids: [A-Za-z0-9_-], starting with a letter or
 * digit, so an id can name a folder and never a path outside it).  A
 * submitted scene is checked by proto_scene_parse with its numbers carried
 * exactly (proto/json.h).  Step counts are JSON integers, never doubles.
 *
 * Like all of proto/, nothing here prints, exits, or touches sockets and
 * files.  Objects: proto_msg_init / proto_msg_free.
 */
#ifndef PROTO_MESSAGES_H
#define PROTO_MESSAGES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PROTO_VERSION 1

/* Size limits, bytes.  A daemon decodes requests up to PROTO_MAX_REQUEST;
 * replies (a result of a shattered 300k-particle run lists every fragment)
 * may reach PROTO_MAX_REPLY. */
#define PROTO_MAX_REQUEST (1u << 20)
#define PROTO_MAX_REPLY (64u << 20)

/* Largest diagnostics.csv a result reply carries, bytes (32 MiB: some
 * 100 000 rows, far beyond the default of about 400). */
#define PROTO_DIAGNOSTICS_MAX (32u << 20)

#define PROTO_JOB_ID_MAX 64   /* [A-Za-z0-9_-]{1,64}, first a letter or digit */
#define PROTO_NAME_MAX 128    /* printable UTF-8 */
#define PROTO_REQ_ID_MAX 64   /* printable ASCII */
#define PROTO_TEXT_MAX 512    /* error messages, job notes */
#define PROTO_VERSION_TEXT_MAX 32
#define PROTO_OUTCOME_MAX 16
#define PROTO_MAX_JOBS 10000  /* entries in one status or list reply */
#define PROTO_MAX_CAMPAIGN_RUNS 10000 /* runs in one campaign (proto/campaign.h PROTO_CAMPAIGN_MAX_RUNS) */
#define PROTO_LIST_DEFAULT 100
#define PROTO_PRIORITY_MIN (-100)
#define PROTO_PRIORITY_MAX 100
#define PROTO_MAX_INT 9007199254740991.0 /* 2^53 - 1: integers above are not exact in JSON */

/* Nullable integers (counts that may be unknown) hold PROTO_NONE; nullable
 * numbers hold NaN.  Both travel as JSON null. */
#define PROTO_NONE (-1)

typedef enum proto_op {
    PROTO_OP_PING = 0,
    PROTO_OP_SUBMIT,
    PROTO_OP_STATUS,
    PROTO_OP_RESULT,
    PROTO_OP_CANCEL,
    PROTO_OP_LIST,
    PROTO_OP_CAMPAIGN_SUBMIT,
    PROTO_OP_CAMPAIGN_STATUS,
    PROTO_OP_CAMPAIGN_LIST,
    PROTO_OP_CAMPAIGN_CANCEL,
    PROTO_OP_ERROR, /* replies only */
    PROTO_OP_COUNT
} proto_op;

/* Job states.  queued -> running -> done | failed; cancelled from queued or
 * running.  A job interrupted by a daemon shutdown or crash is queued again
 * (and resumes from its newest valid checkpoint). */
typedef enum proto_job_state {
    PROTO_STATE_QUEUED = 0,
    PROTO_STATE_RUNNING,
    PROTO_STATE_DONE,
    PROTO_STATE_FAILED,
    PROTO_STATE_CANCELLED,
    PROTO_STATE_COUNT
} proto_job_state;

/* error.code of an error reply. */
typedef enum proto_error_code {
    PROTO_E_BAD_REQUEST = 0, /* not a valid message; the message names the field */
    PROTO_E_VERSION,         /* "v" is not PROTO_VERSION */
    PROTO_E_UNKNOWN_OP,      /* "op" names no request */
    PROTO_E_NOT_FOUND,       /* no job (or campaign) with that id */
    PROTO_E_CONFLICT,        /* the job id is taken by another scene, the campaign name by another
                                definition; cancel of a finished job */
    PROTO_E_NOT_FINISHED,    /* result of a job that has not finished */
    PROTO_E_LIMIT,           /* too many queued jobs, too many particles, too large */
    PROTO_E_INVALID_SCENE,   /* the scene parsed but its physics was refused (stability, ...) */
    PROTO_E_SHUTTING_DOWN,   /* the daemon is stopping and takes no new jobs */
    PROTO_E_INTERNAL,        /* the daemon failed (out of memory, disk) */
    PROTO_E_COUNT
} proto_error_code;

/* Status of the codec functions. */
typedef enum proto_status {
    PROTO_OK = 0,
    PROTO_EBADMSG,    /* malformed or invalid; err names the field */
    PROTO_EVERSION,   /* unsupported protocol version */
    PROTO_EUNKNOWN_OP,
    PROTO_ETOOBIG,    /* longer than the limit */
    PROTO_ENOMEM
} proto_status;

const char *proto_strerror(proto_status st);
const char *proto_op_name(proto_op op);
/* The program version this build speaks for (DUST_VERSION of the engine it
 * was built with), for `--version` and the ping reply: programs that only
 * talk the protocol (the client) need nothing else of core/. */
const char *proto_program_version(void);
/* The name of an outcome class as results and replies spell it
 * ("sticking", "bouncing", "fragmentation"; "unknown" out of range). */
const char *proto_outcome_name(dust_outcome o);
const char *proto_state_name(proto_job_state s);
const char *proto_error_name(proto_error_code c);
/* The error code an error reply carries for a failed decode. */
proto_error_code proto_status_code(proto_status st);
/* Parses a state name; returns false when unknown. */
bool proto_state_parse(const char *name, proto_job_state *out);

/* A whole, finished or unfinished state: done, failed, cancelled. */
bool proto_state_final(proto_job_state s);

/* One job in a status or list reply, and in the daemon's status files. */
typedef struct proto_job_status {
    char job[PROTO_JOB_ID_MAX + 1];
    char name[PROTO_NAME_MAX + 1];
    proto_job_state state;
    int64_t priority;
    int64_t n_particles;      /* PROTO_NONE until the job was built */
    int64_t step;
    int64_t max_steps;        /* PROTO_NONE until the job was built */
    double time;              /* simulated time, s */
    double max_time;          /* the scene's stop.max_time, s */
    double fraction;          /* time / max_time, in [0, 1] */
    double steps_per_s;       /* moving average; NaN unknown */
    double eta_s;             /* wall seconds to max_time at that rate; NaN unknown */
    int64_t decidable_step;   /* the earliest step the stopping rule can decide at (first check
                                 at or after stop.min_time, dust_progress); PROTO_NONE when the
                                 run does not stop once decided, or cannot decide before max_time */
    double decidable_time;    /* its simulated time, s; NaN with decidable_step PROTO_NONE */
    double eta_decidable_s;   /* wall seconds to decidable_step at the rate; NaN unknown, none or
                                 passed (the rule is checking) */
    int64_t contacts;
    int64_t n_largest;        /* N_lar at the last outcome check; PROTO_NONE before */
    int64_t checkpoint_step;  /* step of the newest checkpoint; PROTO_NONE if none */
    double checkpoint_time;   /* when it was written, Unix time s; NaN if none */
    double submitted;         /* Unix time s */
    double started, finished; /* Unix time s; NaN not yet */
    double wall_seconds;      /* wall time spent running, all daemon sessions, s */
    int64_t resumed_step;     /* step the last session resumed from; PROTO_NONE if never */
    char message[PROTO_TEXT_MAX + 1]; /* why it failed, or a note; "" none */
} proto_job_status;

/* Fields of a result reply that the codec checks and extracts; the whole
 * document travels verbatim in proto_msg.result_json. */
typedef struct proto_result_summary {
    int64_t n_total, n_largest, n_fragments, steps;
    double f_gro;             /* NaN (null) for pair scenes */
    dust_outcome outcome;
    int64_t *fragments;       /* n_fragment_sizes sizes, descending */
    size_t n_fragment_sizes;
    double time, wall_seconds; /* s */
    double energy_drift;      /* J */
    dust_energy energy_initial, energy_final; /* the books of docs/model.md §12, J */
    dust_scene scene;         /* the resolved scene */
} proto_result_summary;

/* One run of a campaign in a campaign_status reply (runs in the campaign's
 * order, proto/campaign.h). */
typedef struct proto_run_status {
    char job[PROTO_JOB_ID_MAX + 1];  /* the run's id, also its job id */
    int64_t point, run;              /* its point (0-based) and run index k (1-based) */
    proto_job_state state;
    int64_t n_particles;             /* PROTO_NONE until known (built, or estimated from the scene) */
    int64_t step;
    int64_t max_steps;               /* PROTO_NONE until known */
    int64_t n_largest;               /* N_lar: the result's once done, else as of the last check; PROTO_NONE */
    double f_gro;                    /* the result's, once done; NaN before */
    char outcome[PROTO_OUTCOME_MAX + 1]; /* the result's, once done; "" before */
    double wall_seconds;             /* s, so far */
    double predicted_s;              /* the cost model's wall time of the whole run, s; NaN uncalibrated */
    double x;                        /* a threshold search's run: its value of the search key; NaN otherwise */
} proto_run_status;

/* One group of a threshold search in a campaign_status reply (proto/campaign.h
 * "Threshold search"; absent for other campaigns). */
#define PROTO_SEARCH_PHASE_MAX 16
typedef struct proto_search_group {
    int64_t point;                   /* the group: its point of vary (0-based) */
    int64_t runs;                    /* slots chosen so far (runs used of the budget) */
    int64_t finished;                /* of them finished (done, failed or cancelled) */
    int64_t successes, failures;     /* outcomes in the posterior */
    double x_c, x_sd;                /* posterior mean and sd of the threshold; NaN before any outcome */
    double ci68_lo, ci68_hi;         /* its 68 % credible interval */
    double ci95_lo, ci95_hi;         /* its 95 % credible interval */
    char phase[PROTO_SEARCH_PHASE_MAX + 1]; /* "searching", "precision" (stopped: sd <= precision), "budget" */
    bool stopped;                    /* no more slots will be chosen */
    bool done;                       /* stopped and every chosen run finished */
} proto_search_group;

/* One campaign in a campaign_list reply. */
typedef struct proto_campaign_summary {
    char campaign[PROTO_JOB_ID_MAX + 1];
    proto_job_state state;
    double submitted;                /* Unix s */
    int64_t runs, queued, running, done, failed, cancelled;
} proto_campaign_summary;

struct proto_campaign; /* proto/campaign.h */

/* Every field of every message; which ones a message uses is given by the
 * table (op, request or reply).  Owned memory: jobs, scene_json,
 * result_json, result.fragments (proto_msg_free). */
typedef struct proto_msg {
    proto_op op;
    bool reply;
    bool ok;                         /* replies: false only for op error */
    int64_t v;
    char req[PROTO_REQ_ID_MAX + 1];  /* "" none */

    /* submit / status / result / cancel */
    char job[PROTO_JOB_ID_MAX + 1];  /* "" none (optional in submit and status) */
    char name[PROTO_NAME_MAX + 1];   /* submit: optional label */
    int64_t priority;                /* submit: higher runs first; default 0 */
    dust_scene scene;                /* submit request */
    char *scene_json;                /* submit request: the scene's JSON text, exact (numbers as
                                        "%.17g"); decode sets it; encode sends it verbatim when
                                        set (after checking it with proto_scene_parse), else
                                        proto_scene_to_json(&scene) */
    bool existing;                   /* submit reply: the id was known, nothing new created */
    proto_job_state state;           /* submit / cancel reply */

    /* list request */
    unsigned states;                 /* bit (1u << state) per wanted state; 0: all */
    char name_prefix[PROTO_NAME_MAX + 1];
    int64_t limit;

    /* ping reply */
    char version[PROTO_VERSION_TEXT_MAX + 1];
    int64_t protocol;
    double uptime;                   /* s */
    int64_t workers, threads_per_job, running, queued, jobs_total, max_queued, max_particles;

    /* status / list reply */
    proto_job_status *jobs;
    size_t n_jobs;
    int64_t more;                    /* jobs left out (PROTO_MAX_JOBS or the limit) */

    bool diagnostics;                /* result request: also send the job's diagnostics.csv (sent
                                        only when true, so older servers see the request unchanged) */

    /* result reply */
    char *result_json;               /* the result.json document, exact */
    char *diagnostics_csv;           /* result reply to a request with diagnostics: the job's
                                        DIR/diagnostics.csv, exact; NULL when it has none */
    proto_result_summary result;

    /* campaigns */
    char campaign[PROTO_JOB_ID_MAX + 1];   /* the campaign's id (its name) */
    char *definition_json;                 /* campaign_submit request, campaign_status reply: the campaign
                                              document, exact; encode sends it (checked) when set, else
                                              definition->text */
    struct proto_campaign *definition;     /* the same, parsed and expanded (decode sets it; owned) */
    int64_t n_campaign_runs;               /* campaign_submit, campaign_cancel reply: runs */
    proto_run_status *runs;                /* campaign_status reply */
    size_t n_runs;
    proto_search_group *groups;            /* campaign_status reply of a threshold search: one per group */
    size_t n_groups;
    proto_campaign_summary *campaigns;     /* campaign_list reply */
    size_t n_campaigns;
    double submitted;                      /* campaign_status reply: Unix s */
    double eta_s;                          /* wall seconds until every run has ended; NaN unknown */
    double remaining_s;                    /* predicted wall seconds of the work left, summed over runs; NaN */
    double cost_per_particle_step;         /* the cost model's calibration, s; NaN before any job finished */
    int64_t calibrated_on;                 /* finished jobs it was calibrated on */
    int64_t cancelled;                     /* campaign_cancel reply: runs cancelled (by it or before) */

    /* error reply */
    proto_error_code code;
    char message[PROTO_TEXT_MAX + 1];
} proto_msg;

/* Fills every field with its default for (op, reply). */
void proto_msg_init(proto_msg *m, proto_op op, bool reply);
void proto_msg_free(proto_msg *m);

/* An error reply: init as op error, code and printf-style message
 * (truncated to PROTO_TEXT_MAX, control characters replaced). */
void proto_msg_error(proto_msg *m, proto_error_code code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Decodes one request (reply = false) or reply (reply = true).  buf need not
 * be NUL-terminated.  On failure out is left initialised and empty (safe to
 * proto_msg_free), the return says which kind of failure, and err names the
 * field.  out->op is set as soon as the op is known (so that an error reply
 * can say what it answers). */
proto_status proto_decode(const void *buf, size_t len, bool reply, proto_msg *out, char *err, size_t errlen);

/* Encodes a message as compact JSON (malloc'd, NUL-terminated, *len bytes
 * without the NUL; free with free()).  Every field is checked against the
 * table first, so a bad value supplied by a user (e.g. a job id from the
 * command line) is refused with the same message a daemon would give.
 * Returns NULL with err filled on failure. */
char *proto_encode(const proto_msg *m, size_t *len, char *err, size_t errlen);

/* A job status with every field at its default (unknowns null). */
void proto_job_status_init(proto_job_status *s);

/* A campaign run status / summary with every field at its default. */
void proto_run_status_init(proto_run_status *r);
void proto_campaign_summary_init(proto_campaign_summary *s);
void proto_search_group_init(proto_search_group *g);

/* Walks the table: calls fn for each row with the messages it belongs to
 * (e.g. "submit request, status request") and its path ("jobs[].step"). */
void proto_messages_each_field(void (*fn)(const char *messages, const char *path, void *arg), void *arg);

/* Checks that s is a valid job id (the rule above); err says why not. */
bool proto_job_id_valid(const char *s, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif /* PROTO_MESSAGES_H */
