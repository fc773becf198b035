/*
 * slurm_cmd.c -- Slurm's client commands and the slurm.json record
 * (slurm_cmd.h).
 *
 * Layout: ids and states; squeue (one line per job, fields split at '|',
 * the reason last because it may hold anything but a newline); scontrol
 * show job (KEY=VALUE words, the comment a line of its own); scancel;
 * sbatch; the extra sbatch arguments (an allow-list); the record.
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

int slurm_listing_parse(char *text, slurm_listing *out, char *err, size_t errlen)
{
    out->v = NULL;
    out->n = 0;
    size_t lines = 0;
    for (const char *p = text; *p; p++)
        lines += *p == '\n';
    out->v = calloc(lines + 1, sizeof *out->v);
    if (out->v == NULL) {
        snprintf(err, errlen, "out of memory listing Slurm jobs");
        return -1;
    }
    for (char *line = text; line != NULL && *line;) {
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
    return 0;
}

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
    int rc = slurm_listing_parse(res.out, out, err, errlen);
    proc_result_free(&res);
    return rc;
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

const slurm_job_entry *slurm_listing_find_ours(const slurm_listing *l, const char *id, const char *token)
{
    if (id[0] == '\0' || token[0] == '\0')
        return NULL;
    const slurm_job_entry *e = slurm_listing_find(l, id);
    return e != NULL && strcmp(e->comment, token) == 0 ? e : NULL;
}

/* --------------------------------------------------------------- scontrol */

/* Multi-line output: "   Key=Value Key=Value" lines, records parted by a
 * blank line; the optional Comment (which may hold blanks) has a line of
 * its own, so its value is the rest of that line. */
void slurm_show_parse(const char *text, slurm_job_detail *d)
{
    memset(d, 0, sizeof *d);
    d->restarts = -1;
    bool started = false;
    for (const char *line = text; *line;) {
        const char *eol = line + strcspn(line, "\n");
        const char *w = line;
        while (w < eol && (*w == ' ' || *w == '\t'))
            w++;
        if (w == eol || *w == '\r') {
            if (started)
                break; /* the first record only (an array job prints one per task) */
        } else if (strncmp(w, "Comment=", 8) == 0) {
            field(d->comment, sizeof d->comment, w + 8, eol);
        } else {
            started = true;
            while (w < eol) {
                const char *e = w;
                while (e < eol && *e != ' ' && *e != '\t')
                    e++;
                const char *eq = memchr(w, '=', (size_t)(e - w));
                if (eq != NULL) {
                    size_t kl = (size_t)(eq - w);
                    if (kl == 5 && strncmp(w, "JobId", kl) == 0)
                        field(d->id, sizeof d->id, eq + 1, e);
                    else if (kl == 8 && strncmp(w, "JobState", kl) == 0)
                        field(d->state, sizeof d->state, eq + 1, e);
                    else if (kl == 8 && strncmp(w, "ExitCode", kl) == 0)
                        field(d->exit_code, sizeof d->exit_code, eq + 1, e);
                    else if (kl == 6 && strncmp(w, "Reason", kl) == 0)
                        field(d->reason, sizeof d->reason, eq + 1, e);
                    else if (kl == 9 && strncmp(w, "BatchHost", kl) == 0)
                        field(d->host, sizeof d->host, eq + 1, e);
                    else if (kl == 8 && strncmp(w, "Restarts", kl) == 0)
                        d->restarts = strtoll(eq + 1, NULL, 10);
                    else if (kl == 6 && strncmp(w, "UserId", kl) == 0) {
                        /* NAME(UID) */
                        const char *o = memchr(eq + 1, '(', (size_t)(e - eq - 1));
                        if (o != NULL) {
                            const char *c = o + 1;
                            while (c < e && *c >= '0' && *c <= '9')
                                c++;
                            if (c < e && *c == ')' && c > o + 1)
                                field(d->uid, sizeof d->uid, o + 1, c);
                        }
                    }
                }
                w = e;
                while (w < eol && (*w == ' ' || *w == '\t'))
                    w++;
            }
        }
        line = *eol ? eol + 1 : eol;
    }
    /* "STATE+" in some versions, as in squeue */
    d->state[strspn(d->state, "ABCDEFGHIJKLMNOPQRSTUVWXYZ_")] = '\0';
}

int slurm_show(const char *id, slurm_job_detail *d, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    d->restarts = -1;
    if (!slurm_id_valid(id)) {
        snprintf(err, errlen, "not a Slurm job id: '%.30s'", id);
        return -1;
    }
    const char *argv[] = {"scontrol", "show", "job", id, NULL};
    proc_result res;
    if (proc_run(argv, SLURM_CMD_TIMEOUT_S, SLURM_SMALL_MAX, &res, err, errlen) != 0) {
        proc_result_free(&res);
        return -1;
    }
    if (res.status != 0 || res.timed_out || res.signal != 0) {
        /* "slurm_load_jobs error: Invalid job id specified": Slurm has
         * forgotten it (or never had it) */
        int rc = !res.timed_out && res.signal == 0 && strstr(res.err, "Invalid job id") != NULL ? 1 : -1;
        proc_describe(err, errlen, "scontrol", &res);
        proc_result_free(&res);
        return rc;
    }
    slurm_show_parse(res.out, d);
    proc_result_free(&res);
    if (d->id[0] == '\0' || d->state[0] == '\0') {
        snprintf(err, errlen, "scontrol show job %s printed no job record", id);
        return -1;
    }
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

/* ------------------------------------------------------ sbatch arguments */

typedef enum { ARG_NONE, ARG_REQUIRED, ARG_OPTIONAL } arg_kind;

typedef struct sbatch_option {
    const char *name;
    arg_kind arg;
} sbatch_option;

/* The sbatch options an extra argument may give: resources, scheduling,
 * mail, environment.  Everything else is refused: the options the executor
 * sets itself (below), and those that break what it relies on -- a job it
 * can list, signal and find by its comment in the default cluster, one
 * submission that prints its id: --clusters, --test-only, --hold, --help,
 * --usage, --version, --uid, --gid, --time-min, --ntasks-per-*, ... */
static const sbatch_option allowed[] = {
    {"acctg-freq", ARG_REQUIRED},      {"begin", ARG_REQUIRED},          {"constraint", ARG_REQUIRED},
    {"contiguous", ARG_NONE},          {"core-spec", ARG_REQUIRED},      {"cores-per-socket", ARG_REQUIRED},
    {"cpu-freq", ARG_REQUIRED},        {"cpus-per-gpu", ARG_REQUIRED},   {"deadline", ARG_REQUIRED},
    {"delay-boot", ARG_REQUIRED},      {"dependency", ARG_REQUIRED},     {"exclude", ARG_REQUIRED},
    {"exclusive", ARG_OPTIONAL},       {"export", ARG_OPTIONAL},         {"export-file", ARG_REQUIRED},
    {"extra-node-info", ARG_REQUIRED}, {"get-user-env", ARG_OPTIONAL},   {"gpu-bind", ARG_REQUIRED},
    {"gpu-freq", ARG_REQUIRED},        {"gpus", ARG_REQUIRED},           {"gpus-per-node", ARG_REQUIRED},
    {"gpus-per-socket", ARG_REQUIRED}, {"gpus-per-task", ARG_REQUIRED},  {"gres", ARG_REQUIRED},
    {"gres-flags", ARG_REQUIRED},      {"hint", ARG_REQUIRED},           {"licenses", ARG_REQUIRED},
    {"mail-type", ARG_REQUIRED},       {"mail-user", ARG_REQUIRED},      {"mcs-label", ARG_REQUIRED},
    {"mem", ARG_REQUIRED},             {"mem-bind", ARG_REQUIRED},       {"mem-per-cpu", ARG_REQUIRED},
    {"mem-per-gpu", ARG_REQUIRED},     {"mincpus", ARG_REQUIRED},        {"network", ARG_REQUIRED},
    {"nice", ARG_OPTIONAL},            {"nodelist", ARG_REQUIRED},       {"overcommit", ARG_NONE},
    {"oversubscribe", ARG_NONE},       {"power", ARG_REQUIRED},          {"prefer", ARG_REQUIRED},
    {"priority", ARG_REQUIRED},        {"profile", ARG_REQUIRED},        {"propagate", ARG_OPTIONAL},
    {"qos", ARG_REQUIRED},             {"quiet", ARG_NONE},              {"reboot", ARG_NONE},
    {"reservation", ARG_REQUIRED},     {"sockets-per-node", ARG_REQUIRED}, {"spread-job", ARG_NONE},
    {"switches", ARG_REQUIRED},        {"thread-spec", ARG_REQUIRED},    {"threads-per-core", ARG_REQUIRED},
    {"tmp", ARG_REQUIRED},             {"use-min-nodes", ARG_NONE},      {"wckey", ARG_REQUIRED},
};

/* The options the executor sets itself (the contract of the job script and
 * of re-adoption), for the message only: what an abbreviation would become. */
static const char *const owned[] = {
    "account", "array", "chdir", "comment", "cpus-per-task", "error", "input", "job-name", "nodes", "no-requeue",
    "ntasks", "open-mode", "output", "parsable", "partition", "requeue", "signal", "time", "wait", "wrap",
};

static int refuse_option(const char *w, size_t namelen, char *err, size_t errlen)
{
    for (size_t i = 0; i < sizeof owned / sizeof owned[0]; i++)
        if (strncmp(owned[i], w + 2, namelen) == 0) {
            snprintf(err, errlen,
                     "slurm-sbatch-args: %.60s %s --%s, which dustdemd sets itself (see dustdemd serve --help)", w,
                     strlen(owned[i]) == namelen ? "is" : "would be read by sbatch as", owned[i]);
            return -1;
        }
    snprintf(err, errlen,
             "slurm-sbatch-args: %.60s is not one of the sbatch options dustdemd passes on (resources, scheduling, "
             "mail, environment: --qos=, --mem=, --gres=, --constraint=, ... written out in full; README, "
             "\"Running on a Slurm cluster\")",
             w);
    return -1;
}

int slurm_sbatch_args_split(char *buf, const char **words, int cap, int *n, char *err, size_t errlen)
{
    *n = 0;
    for (char *p = buf; *p;) {
        while (*p == ' ' || *p == '\t')
            *p++ = '\0';
        if (*p == '\0')
            break;
        char *w = p;
        while (*p && *p != ' ' && *p != '\t')
            p++;
        if (*p)
            *p++ = '\0';
        for (const char *c = w; *c; c++)
            if ((unsigned char)*c < 32 || *c == 127) {
                snprintf(err, errlen, "slurm-sbatch-args: control characters are not allowed");
                return -1;
            }
        if (w[0] != '-') {
            snprintf(err, errlen, "slurm-sbatch-args: '%.60s' is not an option (each word must start with -)", w);
            return -1;
        }
        if (w[1] != '-') {
            /* getopt reads "-Qpzz" as -Q -p zz: short options (and bundles
             * of them) are refused as a whole, every one has a long form */
            snprintf(err, errlen, "slurm-sbatch-args: %.60s: short options are not passed on; write the long form "
                                  "in full (--qos=normal, not -q normal)", w);
            return -1;
        }
        size_t namelen = strcspn(w + 2, "=");
        if (namelen == 0) {
            snprintf(err, errlen, "slurm-sbatch-args: '%.60s' is not an option", w);
            return -1;
        }
        /* exact names only: getopt_long takes an exact match as it is and
         * would read any shorter word as the option it abbreviates */
        const sbatch_option *o = NULL;
        for (size_t i = 0; i < sizeof allowed / sizeof allowed[0] && o == NULL; i++)
            if (strlen(allowed[i].name) == namelen && strncmp(allowed[i].name, w + 2, namelen) == 0)
                o = &allowed[i];
        if (o == NULL)
            return refuse_option(w, namelen, err, errlen);
        bool value = w[2 + namelen] == '=';
        if (o->arg == ARG_REQUIRED && (!value || w[3 + namelen] == '\0')) {
            /* without '=' sbatch would take the next word as the value */
            snprintf(err, errlen, "slurm-sbatch-args: give the value of --%s after '=' (--%s=VALUE)", o->name,
                     o->name);
            return -1;
        }
        if (o->arg == ARG_NONE && value) {
            snprintf(err, errlen, "slurm-sbatch-args: --%s takes no value", o->name);
            return -1;
        }
        if (*n >= cap) {
            snprintf(err, errlen, "slurm-sbatch-args: more than %d words", cap);
            return -1;
        }
        words[(*n)++] = w;
    }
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
