/*
 * slurm_cmd.c -- Slurm's client commands and the slurm.json record
 * (slurm_cmd.h).
 *
 * Layout: ids and states; squeue (one line per job, fields split at '|',
 * the reason last because it may hold anything but a newline); scontrol
 * show job (KEY=VALUE words); scancel; sbatch; the record.
 */
#define _POSIX_C_SOURCE 200809L

#include "slurm_cmd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "files.h"
#include "json.h"
#include "proc.h"

#define SLURM_LIST_MAX (32u << 20) /* squeue output kept: ~300,000 jobs */
#define SLURM_SMALL_MAX (64u << 10)

bool slurm_id_valid(const char *s)
{
    size_t n = strlen(s);
    return n > 0 && n < SLURM_ID_MAX && strspn(s, "0123456789_") == n && s[0] != '_';
}

bool slurm_state_terminal(const char *state)
{
    static const char *const ended[] = {"BOOT_FAIL", "CANCELLED", "COMPLETED", "DEADLINE", "FAILED",
                                        "NODE_FAIL", "OUT_OF_MEMORY", "PREEMPTED", "TIMEOUT", "REVOKED"};
    for (size_t i = 0; i < sizeof ended / sizeof ended[0]; i++)
        if (strcmp(state, ended[i]) == 0)
            return true;
    return false;
}

/* Runs argv with the usual limits; 0 when it ran and exited 0, else -1
 * with err saying what happened. */
static int run_ok(const char *const *argv, size_t max_out, proc_result *res, char *err, size_t errlen)
{
    if (proc_run(argv, SLURM_CMD_TIMEOUT_S, max_out, res, err, errlen) != 0)
        return -1;
    if (res->status != 0) {
        proc_describe(err, errlen, argv[0], res);
        return -1;
    }
    return 0;
}

/* Copies the field [a, b) into dst (cap bytes), trimmed. */
static void field(char *dst, size_t cap, const char *a, const char *b)
{
    while (a < b && (*a == ' ' || *a == '\t'))
        a++;
    while (b > a && (b[-1] == ' ' || b[-1] == '\t' || b[-1] == '\r'))
        b--;
    size_t n = (size_t)(b - a);
    if (n >= cap)
        n = cap - 1;
    memcpy(dst, a, n);
    dst[n] = '\0';
}

/* ----------------------------------------------------------------- squeue */

int slurm_list(const char *uid, slurm_listing *out, char *err, size_t errlen)
{
    out->v = NULL;
    out->n = 0;
    char user[48];
    snprintf(user, sizeof user, "--user=%s", uid);
    const char *argv[] = {"squeue", "--noheader", "--states=all", user, "--format=%A|%T|%B|%k|%r", NULL};
    proc_result res;
    if (run_ok(argv, SLURM_LIST_MAX, &res, err, errlen) != 0) {
        proc_result_free(&res);
        return -1;
    }
    if (res.out_truncated) {
        snprintf(err, errlen, "squeue printed more than %u bytes", SLURM_LIST_MAX);
        proc_result_free(&res);
        return -1;
    }
    size_t lines = 0;
    for (const char *p = res.out; *p; p++)
        lines += *p == '\n';
    out->v = calloc(lines + 1, sizeof *out->v);
    if (out->v == NULL) {
        snprintf(err, errlen, "out of memory listing Slurm jobs");
        proc_result_free(&res);
        return -1;
    }
    for (char *line = res.out; line != NULL && *line;) {
        char *next = strchr(line, '\n');
        if (next != NULL)
            *next++ = '\0';
        const char *f[5];
        size_t nf = 0;
        f[nf++] = line;
        for (char *p = line; *p && nf < 5; p++)
            if (*p == '|') {
                *p = '\0';
                f[nf++] = p + 1;
            }
        if (nf == 5) {
            slurm_job_entry *e = &out->v[out->n];
            field(e->id, sizeof e->id, f[0], f[0] + strlen(f[0]));
            field(e->state, sizeof e->state, f[1], f[1] + strlen(f[1]));
            field(e->host, sizeof e->host, f[2], f[2] + strlen(f[2]));
            field(e->comment, sizeof e->comment, f[3], f[3] + strlen(f[3]));
            field(e->reason, sizeof e->reason, f[4], f[4] + strlen(f[4]));
            /* "STATE+" (COMPLETED+ ...) in some versions: keep the word */
            e->state[strspn(e->state, "ABCDEFGHIJKLMNOPQRSTUVWXYZ_")] = '\0';
            if (slurm_id_valid(e->id))
                out->n++;
        }
        line = next;
    }
    proc_result_free(&res);
    return 0;
}

void slurm_listing_free(slurm_listing *l)
{
    free(l->v);
    l->v = NULL;
    l->n = 0;
}

const slurm_job_entry *slurm_listing_find(const slurm_listing *l, const char *id)
{
    for (size_t i = 0; i < l->n; i++)
        if (strcmp(l->v[i].id, id) == 0)
            return &l->v[i];
    return NULL;
}

/* --------------------------------------------------------------- scontrol */

int slurm_show(const char *id, slurm_job_detail *d, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    d->restarts = -1;
    if (!slurm_id_valid(id)) {
        snprintf(err, errlen, "not a Slurm job id: '%.30s'", id);
        return -1;
    }
    const char *argv[] = {"scontrol", "--oneliner", "show", "job", id, NULL};
    proc_result res;
    if (run_ok(argv, SLURM_SMALL_MAX, &res, err, errlen) != 0) {
        proc_result_free(&res);
        return -1;
    }
    /* KEY=VALUE words; the values we read hold no blanks */
    for (char *w = res.out; *w;) {
        while (*w == ' ' || *w == '\n')
            w++;
        char *e = w + strcspn(w, " \n");
        char *eq = memchr(w, '=', (size_t)(e - w));
        if (eq != NULL) {
            size_t kl = (size_t)(eq - w);
            if (kl == 8 && strncmp(w, "JobState", kl) == 0)
                field(d->state, sizeof d->state, eq + 1, e);
            else if (kl == 8 && strncmp(w, "ExitCode", kl) == 0)
                field(d->exit_code, sizeof d->exit_code, eq + 1, e);
            else if (kl == 6 && strncmp(w, "Reason", kl) == 0)
                field(d->reason, sizeof d->reason, eq + 1, e);
            else if (kl == 9 && strncmp(w, "BatchHost", kl) == 0)
                field(d->host, sizeof d->host, eq + 1, e);
            else if (kl == 8 && strncmp(w, "Restarts", kl) == 0)
                d->restarts = strtoll(eq + 1, NULL, 10);
        }
        w = e;
    }
    proc_result_free(&res);
    return 0;
}

/* ---------------------------------------------------------------- scancel */

int slurm_cancel(const char *id, char *err, size_t errlen)
{
    if (!slurm_id_valid(id)) {
        snprintf(err, errlen, "not a Slurm job id: '%.30s'", id);
        return -1;
    }
    const char *argv[] = {"scancel", id, NULL};
    proc_result res;
    int rc = run_ok(argv, SLURM_SMALL_MAX, &res, err, errlen);
    proc_result_free(&res);
    return rc;
}

/* ----------------------------------------------------------------- sbatch */

/* What sbatch says when the controller did not answer (try again later)
 * rather than refusing the job. */
static bool transient_error(const proc_result *res)
{
    static const char *const words[] = {"Unable to contact", "Socket timed out", "Connection refused",
                                        "temporarily unavailable", "Zero Bytes were transmitted",
                                        "Communication connection failure", "Unable to establish"};
    if (res->timed_out || res->signal != 0)
        return true;
    for (size_t i = 0; i < sizeof words / sizeof words[0]; i++)
        if (strstr(res->err, words[i]) != NULL)
            return true;
    return false;
}

int slurm_submit(const char *const *argv, char *id, size_t idcap, bool *transient, char *err, size_t errlen)
{
    id[0] = '\0';
    *transient = false;
    proc_result res;
    if (proc_run(argv, SLURM_CMD_TIMEOUT_S, SLURM_SMALL_MAX, &res, err, errlen) != 0) {
        proc_result_free(&res);
        return -1;
    }
    if (res.status != 0 || res.timed_out) {
        *transient = transient_error(&res);
        proc_describe(err, errlen, "sbatch", &res);
        proc_result_free(&res);
        return -1;
    }
    /* --parsable: "ID" or "ID;CLUSTER" */
    char got[64];
    const char *o = res.out;
    field(got, sizeof got, o, o + strcspn(o, ";\n"));
    proc_result_free(&res);
    if (!slurm_id_valid(got) || strlen(got) >= idcap) {
        snprintf(err, errlen, "sbatch --parsable printed '%.40s', not a job id", got);
        return -1;
    }
    memcpy(id, got, strlen(got) + 1);
    return 0;
}

/* ----------------------------------------------------------------- record */

int slurm_record_read(const char *dir, slurm_record *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    r->step_at_submit = -1;
    char *path = files_join(dir, SLURM_RECORD_NAME);
    if (path == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    char *text = NULL;
    size_t len = 0;
    struct stat sb;
    if (stat(path, &sb) != 0) {
        free(path);
        return 1;
    }
    int rc = files_read_all(path, SLURM_SMALL_MAX, &text, &len, err, errlen);
    if (rc != 0) {
        free(path);
        return -1;
    }
    cJSON *o = cJSON_ParseWithLength(text, len);
    free(text);
    const cJSON *id = cJSON_GetObjectItemCaseSensitive(o, "slurm_job_id");
    const cJSON *tok = cJSON_GetObjectItemCaseSensitive(o, "token");
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(o, "state");
    if (!cJSON_IsObject(o) || !cJSON_IsString(tok) || !cJSON_IsString(st) ||
        !(cJSON_IsNull(id) || (cJSON_IsString(id) && slurm_id_valid(id->valuestring)))) {
        snprintf(err, errlen, "%s is not a Slurm record of this daemon", path);
        cJSON_Delete(o);
        free(path);
        return -1;
    }
    free(path);
    if (cJSON_IsString(id))
        snprintf(r->job_id, sizeof r->job_id, "%s", id->valuestring);
    snprintf(r->token, sizeof r->token, "%s", tok->valuestring);
    r->submitted = strcmp(st->valuestring, "submitted") == 0;
    const cJSON *v;
    if (cJSON_IsNumber(v = cJSON_GetObjectItemCaseSensitive(o, "attempt")) && v->valuedouble >= 0 &&
        v->valuedouble < 1e6)
        r->attempt = (int)v->valuedouble;
    if (cJSON_IsNumber(v = cJSON_GetObjectItemCaseSensitive(o, "strikes")) && v->valuedouble >= 0 &&
        v->valuedouble < 1e6)
        r->strikes = (int)v->valuedouble;
    if (cJSON_IsNumber(v = cJSON_GetObjectItemCaseSensitive(o, "step_at_submit")) && v->valuedouble >= 0 &&
        v->valuedouble < 9e15)
        r->step_at_submit = (int64_t)v->valuedouble;
    if (cJSON_IsNumber(v = cJSON_GetObjectItemCaseSensitive(o, "submitted")) && isfinite(v->valuedouble))
        r->submitted_at = v->valuedouble;
    cJSON_Delete(o);
    return 0;
}

int slurm_record_write(const char *dir, const slurm_record *r, char *err, size_t errlen)
{
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL;
    ok = ok && proto_json_add(o, "slurm_job_id", r->job_id[0] ? cJSON_CreateString(r->job_id) : cJSON_CreateNull());
    ok = ok && proto_json_add(o, "token", cJSON_CreateString(r->token));
    ok = ok && proto_json_add(o, "state", cJSON_CreateString(r->submitted ? "submitted" : "submitting"));
    ok = ok && proto_json_add_int(o, "attempt", r->attempt);
    ok = ok && proto_json_add_int(o, "strikes", r->strikes);
    ok = ok && proto_json_add(o, "step_at_submit",
                              r->step_at_submit >= 0 ? proto_json_int(r->step_at_submit) : cJSON_CreateNull());
    ok = ok && proto_json_add_number(o, "submitted", r->submitted_at);
    char *text = ok ? cJSON_PrintUnformatted(o) : NULL;
    cJSON_Delete(o);
    if (text == NULL) {
        snprintf(err, errlen, "out of memory encoding %s", SLURM_RECORD_NAME);
        return -1;
    }
    size_t len = strlen(text);
    char *line = malloc(len + 2);
    if (line == NULL) {
        cJSON_free(text);
        snprintf(err, errlen, "out of memory encoding %s", SLURM_RECORD_NAME);
        return -1;
    }
    memcpy(line, text, len);
    line[len] = '\n';
    line[len + 1] = '\0';
    cJSON_free(text);
    int rc = files_write_atomic(dir, SLURM_RECORD_NAME, line, len + 1, err, errlen);
    free(line);
    return rc;
}
