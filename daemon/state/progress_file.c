/*
 * progress_file.c -- DIR/progress.json, the run's report on itself
 * (progress_file.h).
 *
 * Layout: the field table (one row per key: name, kind, where it lives in
 * progress_record), init, encode + write, read + decode.  Numbers go
 * through proto/json.h so that doubles re-read bit for bit and unknown
 * values become null.
 */
#define _POSIX_C_SOURCE 200809L

#include "progress_file.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "files.h"
#include "json.h"
#include "progress.h"

typedef enum pf_kind {
    PF_STATE, /* progress_state as its name */
    PF_EXIT,  /* int, -1 <-> null */
    PF_INT,   /* int64_t, -1 <-> null */
    PF_NUM,   /* double, NaN <-> null */
    PF_TEXT   /* char[size], "" <-> null for the optional ones */
} pf_kind;

typedef struct pf_field {
    const char *name;
    pf_kind kind;
    size_t off, size;
} pf_field;

#define F(name, kind, m) {name, kind, offsetof(progress_record, m), sizeof(((progress_record *)0)->m)}
static const pf_field fields[] = {
    F("state", PF_STATE, state),
    F("exit_status", PF_EXIT, exit_status),
    F("message", PF_TEXT, message),
    F("n_particles", PF_INT, n_particles),
    F("step", PF_INT, step),
    F("max_steps", PF_INT, max_steps),
    F("time", PF_NUM, time),
    F("max_time", PF_NUM, max_time),
    F("contacts", PF_INT, contacts),
    F("n_largest", PF_INT, n_largest),
    F("steps_per_s", PF_NUM, steps_per_s),
    F("eta_s", PF_NUM, eta_s),
    F("decidable_step", PF_INT, decidable_step),
    F("decidable_time", PF_NUM, decidable_time),
    F("eta_decidable_s", PF_NUM, eta_decidable_s),
    F("checkpoint_step", PF_INT, checkpoint_step),
    F("checkpoint_time", PF_NUM, checkpoint_time),
    F("resumed_step", PF_INT, resumed_step),
    F("wall_seconds", PF_NUM, wall_seconds),
    F("updated", PF_NUM, updated),
    F("pid", PF_INT, pid),
    F("host", PF_TEXT, host),
    F("slurm_job_id", PF_TEXT, slurm_job_id),
    F("slurm_restarts", PF_INT, slurm_restarts),
};
#undef F
#define N_FIELDS (sizeof fields / sizeof fields[0])

static const char *const state_names[PROGRESS_N_STATES] = {"running", "stopped", "done", "failed"};

const char *progress_state_name(progress_state s)
{
    return s >= 0 && s < PROGRESS_N_STATES ? state_names[s] : "unknown";
}

/* Only the safe alphabet of Slurm job ids ("123", "120_7") is kept. */
static void copy_env_id(char *dst, size_t cap, const char *name)
{
    const char *v = getenv(name);
    dst[0] = '\0';
    if (v == NULL || strlen(v) >= cap || strspn(v, "0123456789_") != strlen(v))
        return;
    memcpy(dst, v, strlen(v) + 1);
}

void progress_record_init(progress_record *r)
{
    memset(r, 0, sizeof *r);
    r->state = PROGRESS_RUNNING;
    r->exit_status = -1;
    r->n_particles = r->step = r->max_steps = r->contacts = r->n_largest = -1;
    r->checkpoint_step = r->resumed_step = r->decidable_step = -1;
    r->time = r->max_time = r->steps_per_s = r->eta_s = r->checkpoint_time = NAN;
    r->decidable_time = r->eta_decidable_s = NAN;
    r->wall_seconds = 0.0;
    r->updated = NAN;
    r->pid = (int64_t)getpid();
    if (gethostname(r->host, sizeof r->host - 1) != 0)
        r->host[0] = '\0';
    copy_env_id(r->slurm_job_id, sizeof r->slurm_job_id, "SLURM_JOB_ID");
    const char *rc = getenv("SLURM_RESTART_COUNT");
    r->slurm_restarts = rc != NULL ? strtoll(rc, NULL, 10) : 0;
    if (r->slurm_restarts < 0)
        r->slurm_restarts = 0;
}

/* ---------------------------------------------------------------- write */

static cJSON *encode_field(const progress_record *r, const pf_field *f)
{
    const char *at = (const char *)r + f->off;
    switch (f->kind) {
    case PF_STATE: {
        progress_state s;
        memcpy(&s, at, sizeof s);
        return cJSON_CreateString(progress_state_name(s));
    }
    case PF_EXIT: {
        int v;
        memcpy(&v, at, sizeof v);
        return v < 0 ? cJSON_CreateNull() : proto_json_int(v);
    }
    case PF_INT: {
        int64_t v;
        memcpy(&v, at, sizeof v);
        return v < 0 ? cJSON_CreateNull() : proto_json_int(v);
    }
    case PF_NUM: {
        double v;
        memcpy(&v, at, sizeof v);
        return proto_json_number(v);
    }
    case PF_TEXT:
        return at[0] == '\0' && strcmp(f->name, "message") != 0 ? cJSON_CreateNull() : cJSON_CreateString(at);
    }
    return NULL;
}

int progress_file_write(const char *dir, progress_record *r, char *err, size_t errlen)
{
    r->updated = progress_unix_now();
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL;
    for (size_t i = 0; i < N_FIELDS && ok; i++)
        ok = proto_json_add(o, fields[i].name, encode_field(r, &fields[i])) != NULL;
    char *text = ok ? cJSON_Print(o) : NULL;
    cJSON_Delete(o);
    if (text == NULL) {
        snprintf(err, errlen, "out of memory encoding %s", PROGRESS_FILE_NAME);
        return -1;
    }
    size_t len = strlen(text);
    char *line = realloc(text, len + 2);
    if (line == NULL) {
        cJSON_free(text);
        snprintf(err, errlen, "out of memory encoding %s", PROGRESS_FILE_NAME);
        return -1;
    }
    line[len] = '\n';
    line[len + 1] = '\0';
    int rc = files_write_atomic(dir, PROGRESS_FILE_NAME, line, len + 1, err, errlen);
    free(line);
    return rc;
}

/* ----------------------------------------------------------------- read */

static int decode_field(progress_record *r, const pf_field *f, const cJSON *v, char *err, size_t errlen)
{
    char *at = (char *)r + f->off;
    if (cJSON_IsNull(v) && f->kind != PF_STATE && !(f->kind == PF_TEXT && strcmp(f->name, "message") == 0)) {
        return 0; /* stays unknown (the record was initialised) */
    }
    switch (f->kind) {
    case PF_STATE:
        if (cJSON_IsString(v))
            for (int s = 0; s < PROGRESS_N_STATES; s++)
                if (strcmp(v->valuestring, state_names[s]) == 0) {
                    progress_state st = (progress_state)s;
                    memcpy(at, &st, sizeof st);
                    return 0;
                }
        break;
    case PF_EXIT:
    case PF_INT:
        if (cJSON_IsNumber(v) && v->valuedouble >= 0 && v->valuedouble < 9007199254740992.0 &&
            v->valuedouble == floor(v->valuedouble)) {
            if (f->kind == PF_EXIT) {
                if (v->valuedouble > 255)
                    break;
                int iv = (int)v->valuedouble;
                memcpy(at, &iv, sizeof iv);
            } else {
                int64_t iv = (int64_t)v->valuedouble;
                memcpy(at, &iv, sizeof iv);
            }
            return 0;
        }
        break;
    case PF_NUM:
        if (cJSON_IsNumber(v) && isfinite(v->valuedouble)) {
            memcpy(at, &v->valuedouble, sizeof v->valuedouble);
            return 0;
        }
        break;
    case PF_TEXT:
        if (cJSON_IsString(v)) {
            snprintf(at, f->size, "%s", v->valuestring);
            return 0;
        }
        break;
    }
    snprintf(err, errlen, "%s: key %s is %s, not what a progress record holds there", PROGRESS_FILE_NAME, f->name,
             proto_json_type_name(v));
    return -1;
}

int progress_file_read(const char *dir, progress_record *r, char *err, size_t errlen)
{
    progress_record_init(r);
    r->pid = -1;
    r->host[0] = r->slurm_job_id[0] = '\0';
    r->slurm_restarts = 0;
    char *path = files_join(dir, PROGRESS_FILE_NAME);
    if (path == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    char *text = NULL;
    size_t len = 0;
    int rc = files_read_all(path, PROGRESS_FILE_MAX_BYTES, &text, &len, err, errlen);
    free(path);
    if (rc != 0)
        return -1;
    cJSON *o = cJSON_ParseWithLength(text, len);
    free(text);
    if (!cJSON_IsObject(o)) {
        snprintf(err, errlen, "%s/%s is not a JSON object", dir, PROGRESS_FILE_NAME);
        cJSON_Delete(o);
        return -1;
    }
    rc = 0;
    for (size_t i = 0; i < N_FIELDS && rc == 0; i++) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, fields[i].name);
        if (v == NULL) {
            if (fields[i].kind == PF_STATE) {
                snprintf(err, errlen, "%s/%s has no state", dir, PROGRESS_FILE_NAME);
                rc = -1;
            }
            continue;
        }
        rc = decode_field(r, &fields[i], v, err, errlen);
    }
    cJSON_Delete(o);
    return rc;
}
