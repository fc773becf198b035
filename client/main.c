/*
 * main.c -- dustdem: the command line of the job server (library:
 * client.h; protocol: proto/PROTOCOL.md).
 *
 *   dustdem [GLOBAL OPTIONS] VERB [ARGS]
 *     submit SCENE.json [--name N] [--priority P] [--id ID] [--wait]
 *     status [ID] [--json]        watch ID [--interval S]
 *     result ID [--json | --diagnostics]   cancel ID
 *     list [--state S,...] [--name PREFIX] [--limit N] [--json]
 *     ping [--json]               keygen NAME
 *     campaign submit FILE.json [--priority P]
 *     campaign status ID [--json]  campaign report ID --out DIR [--no-figures]
 *     campaign list [--json]       campaign cancel ID
 *   global options (before the verb), each also an environment variable:
 *     --endpoint E     DUSTDEM_ENDPOINT    (default tcp://127.0.0.1:5601)
 *     --timeout S      DUSTDEM_TIMEOUT     seconds per try (default 3)
 *     --retries N      DUSTDEM_RETRIES     tries after the first (default 2)
 *     --server-key F   DUSTDEM_SERVER_KEY  CURVE: the daemon's public key file
 *     --key F          DUSTDEM_KEY         CURVE: this client's secret key file
 *
 * Output: results and tables on stdout; progress (watch, --wait) on stderr,
 * in place on a terminal, a line every two seconds otherwise.  `submit`
 * prints the job id alone on the first line, `campaign submit` the
 * campaign id.  `--json` prints what the
 * daemon sent: for `result` exactly the job's result.json (the same keys
 * and bytes as `dustdemd run` writes, wall_seconds aside).
 *
 * Exit status: 0 ok; 1 the daemon is unreachable or a system error; 2 usage
 * error or a bad scene file (nothing sent); 3 the daemon refused the
 * request; 4 the job has not finished (result); 5 the job ended failed or
 * cancelled (watch, submit --wait, result).
 *
 * The command line is two tables: `options` (every option of every verb:
 * its name, kind, range and where its value goes in `args`) and `verbs`
 * (name, entry point, operands, the options it takes, a summary).  One
 * parser walks them, so every verb checks its arguments the same way and
 * its usage line is generated from the same rows; a verb function receives
 * parsed, range-checked arguments.  The global options are a third table
 * of the same shape, each with its environment variable.
 *
 * Layout: exit codes and shared state; formatting helpers; watch; one
 * function per verb; the tables and the parser; main.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "campaign.h"
#include "client.h"
#include "json.h"
#include "messages.h"
#include "report.h"
#include "result.h"

enum { EXIT_OKAY = 0, EXIT_UNREACHABLE = 1, EXIT_USAGE = 2, EXIT_REFUSED = 3, EXIT_UNFINISHED = 4, EXIT_ENDED = 5 };

#define SCENE_MAX_BYTES (1u << 20)
#define MAX_OPERANDS 2

/* The parsed arguments of one verb (unset: NULL, false, 0 or NaN). */
typedef struct args {
    const char *verb;             /* the verb's name, for messages */
    const char *operand[MAX_OPERANDS];
    int n_operands;
    bool json, wait, no_figures, diagnostics;
    const char *out;              /* campaign report --out */
    const char *name;             /* submit: label; list: name prefix */
    const char *id;               /* submit --id */
    long priority;
    long limit;                   /* 0: the protocol's default */
    double interval;              /* watch, s; NaN: 1 */
    unsigned states;              /* list --state: bit per state */
} args;

static dustclient_options g_opts;

/* ------------------------------------------------------------- helpers */

/* An exit status for a failed call; prints the message. */
static int report(const char *verb, dustclient_status st, const proto_msg *reply, const char *err)
{
    fprintf(stderr, "dustdem %s: %s\n", verb, err);
    switch (st) {
    case DUSTCLIENT_EINVAL:
        return EXIT_USAGE;
    case DUSTCLIENT_ESERVER:
        if (reply->code == PROTO_E_NOT_FINISHED)
            return EXIT_UNFINISHED;
        return EXIT_REFUSED;
    default:
        return EXIT_UNREACHABLE;
    }
}

static int connect_client(const char *verb, dustclient **c)
{
    char err[1024];
    dustclient_status st = dustclient_new(c, &g_opts, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        fprintf(stderr, "dustdem %s: %s\n", verb, err);
        return st == DUSTCLIENT_EINVAL ? EXIT_USAGE : EXIT_UNREACHABLE;
    }
    return EXIT_OKAY;
}

static char *thousands(char *buf, size_t cap, int64_t v)
{
    char digits[32], tmp[48];
    uint64_t u = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
    snprintf(digits, sizeof digits, "%" PRIu64, u);
    size_t nd = strlen(digits), o = 0;
    if (v < 0)
        tmp[o++] = '-';
    for (size_t i = 0; i < nd; i++) {
        if (i > 0 && (nd - i) % 3 == 0)
            tmp[o++] = ',';
        tmp[o++] = digits[i];
    }
    tmp[o] = '\0';
    snprintf(buf, cap, "%s", tmp);
    return buf;
}

static char *when(char *buf, size_t cap, double unix_s)
{
    if (!isfinite(unix_s)) {
        snprintf(buf, cap, "--");
        return buf;
    }
    time_t t = (time_t)unix_s;
    struct tm tm;
    gmtime_r(&t, &tm);
    strftime(buf, cap, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return buf;
}

static const char *count_or_dash(char *buf, size_t cap, int64_t v)
{
    if (v == PROTO_NONE) {
        snprintf(buf, cap, "--");
        return buf;
    }
    return thousands(buf, cap, v);
}

/* The step a decision can first end a running job at, PROTO_NONE when
 * there is none to tell (not running, or it does not stop once decided). */
static int64_t decidable_step_of(const proto_job_status *j)
{
    return j->state == PROTO_STATE_RUNNING ? j->decidable_step : PROTO_NONE;
}

/* "running  41.7%  step 12,510/30,000  1,820 steps/s  decidable from t
 *  2.1e-07 s (ETA 1m02s), at the latest ETA 2m41s  N_lar 800" */
static void progress_text(char *buf, size_t cap, const proto_job_status *j)
{
    char step[32], maxs[32], rate[32] = "--", eta[160], nlar[32];
    thousands(step, sizeof step, j->step);
    count_or_dash(maxs, sizeof maxs, j->max_steps);
    if (!isnan(j->steps_per_s))
        thousands(rate, sizeof rate, (int64_t)llround(j->steps_per_s));
    proto_format_eta(eta, sizeof eta, j->step, decidable_step_of(j), j->decidable_time, j->eta_decidable_s,
                     j->eta_s);
    count_or_dash(nlar, sizeof nlar, j->n_largest);
    snprintf(buf, cap, "%-9s %5.1f%%  step %s/%s  %s steps/s  %s  N_lar %s", proto_state_name(j->state),
             100.0 * j->fraction, step, maxs, rate, eta, nlar);
}

static void print_job_table(const proto_msg *m)
{
    printf("%-24s %-9s %6s %14s %10s %9s %8s %8s  %s\n", "JOB", "STATE", "DONE", "STEP", "STEPS/S", "DECIDABLE",
           "ETA", "N_LAR", "NAME");
    for (size_t i = 0; i < m->n_jobs; i++) {
        const proto_job_status *j = &m->jobs[i];
        char step[32], rate[32] = "--", first[32] = "--", eta[32], nlar[32];
        thousands(step, sizeof step, j->step);
        if (!isnan(j->steps_per_s))
            thousands(rate, sizeof rate, (int64_t)llround(j->steps_per_s));
        int64_t at = decidable_step_of(j);
        if (at != PROTO_NONE && j->step >= at)
            snprintf(first, sizeof first, "checking");
        else if (at != PROTO_NONE)
            proto_format_duration(first, sizeof first, j->eta_decidable_s);
        proto_format_duration(eta, sizeof eta, j->eta_s);
        count_or_dash(nlar, sizeof nlar, j->n_largest);
        printf("%-24s %-9s %5.1f%% %14s %10s %9s %8s %8s  %s\n", j->job, proto_state_name(j->state),
               100.0 * j->fraction, step, rate, first, eta, nlar, j->name);
    }
    if (m->more > 0)
        printf("(%" PRId64 " more)\n", m->more);
}

static void print_job_detail(const proto_job_status *j)
{
    char line[384], a[48], b[48], c[48];
    progress_text(line, sizeof line, j);
    printf("job          %s%s%s%s\n", j->job, j->name[0] ? "  (name \"" : "", j->name, j->name[0] ? "\")" : "");
    printf("state        %s\n", line);
    printf("particles    %s   contacts %s   priority %" PRId64 "\n", count_or_dash(a, sizeof a, j->n_particles),
           thousands(b, sizeof b, j->contacts), j->priority);
    printf("time         %.6g s of %.6g s\n", j->time, j->max_time);
    if (j->decidable_step != PROTO_NONE) {
        char tail[64] = "";
        if (j->state == PROTO_STATE_RUNNING && j->step >= j->decidable_step)
            snprintf(tail, sizeof tail, "; passed, the rule is checking");
        else if (j->state == PROTO_STATE_RUNNING)
            snprintf(tail, sizeof tail, "; ETA %s", proto_format_duration(c, sizeof c, j->eta_decidable_s));
        printf("decidable    from t %.6g s (step %s), the earliest the stopping rule can decide%s\n",
               j->decidable_time, thousands(a, sizeof a, j->decidable_step), tail);
    }
    if (j->checkpoint_step != PROTO_NONE)
        printf("checkpoint   step %s at %s\n", thousands(a, sizeof a, j->checkpoint_step),
               when(b, sizeof b, j->checkpoint_time));
    else
        printf("checkpoint   none yet\n");
    if (j->resumed_step != PROTO_NONE)
        printf("resumed      from step %s after a daemon restart\n", thousands(a, sizeof a, j->resumed_step));
    printf("submitted    %s   started %s   finished %s\n", when(a, sizeof a, j->submitted),
           when(b, sizeof b, j->started), when(c, sizeof c, j->finished));
    printf("wall time    %s\n", proto_format_duration(a, sizeof a, j->wall_seconds));
    if (j->message[0])
        printf("note         %s\n", j->message);
}

/* Reads a whole file (bounded, 1 MiB); NULL after printing why. */
static char *read_file(const char *verb, const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fprintf(stderr, "dustdem %s: cannot open %s: %s\n", verb, path, strerror(errno));
        return NULL;
    }
    char *buf = malloc(SCENE_MAX_BYTES + 1);
    size_t n = buf != NULL ? fread(buf, 1, SCENE_MAX_BYTES + 1, f) : 0;
    bool bad = ferror(f) != 0;
    fclose(f);
    if (buf == NULL || bad || n > SCENE_MAX_BYTES) {
        fprintf(stderr, "dustdem %s: cannot read %s%s\n", verb, path, n > SCENE_MAX_BYTES ? " (larger than 1 MiB)" : "");
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

/* Prints a reply as the daemon sent it (--json). */
static void print_json(const proto_msg *m)
{
    char err[512];
    size_t len;
    char *t = proto_encode(m, &len, err, sizeof err);
    if (t != NULL)
        printf("%s\n", t);
    else
        fprintf(stderr, "dustdem: cannot encode the reply: %s\n", err);
    free(t);
}

/* ------------------------------------------------------------- watch */

/* Polls the job's status until it ends; progress on stderr.  Returns the
 * exit status (0 done, 5 failed/cancelled, 1 unreachable, 3 refused). */
static int watch_job(dustclient *c, const char *id, double interval, bool quiet)
{
    bool tty = isatty(STDERR_FILENO) != 0;
    double print_every = tty ? interval : (interval > 2.0 ? interval : 2.0);
    double last_print = -1e9;
    size_t last_len = 0;
    for (;;) {
        proto_msg rep;
        char err[1024];
        dustclient_status st = dustclient_status_of(c, id, &rep, err, sizeof err);
        if (st != DUSTCLIENT_OK) {
            if (tty && last_len > 0)
                fputc('\n', stderr);
            int rc = report("watch", st, &rep, err);
            proto_msg_free(&rep);
            return rc;
        }
        if (rep.n_jobs != 1) {
            proto_msg_free(&rep);
            fprintf(stderr, "dustdem watch: the daemon sent %zu jobs for one id\n", rep.n_jobs);
            return EXIT_UNREACHABLE;
        }
        const proto_job_status *j = &rep.jobs[0];
        struct timespec ts;
        clock_gettime(CLOCK_MONOTONIC, &ts);
        double now = (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
        bool final = proto_state_final(j->state);
        if (!quiet && (final || now - last_print >= print_every - 1e-3)) {
            char line[384], bar[32];
            int filled = (int)floor(20.0 * j->fraction + 1e-9);
            filled = filled < 0 ? 0 : (filled > 20 ? 20 : filled);
            for (int k = 0; k < 20; k++)
                bar[k] = k < filled ? '#' : '.';
            bar[20] = '\0';
            progress_text(line, sizeof line, j);
            if (tty) {
                char full[448];
                snprintf(full, sizeof full, "[%s] %s", bar, line);
                size_t len = strlen(full);
                int pad = last_len > len ? (int)(last_len - len) : 0;
                fprintf(stderr, "\r%s%*s%s", full, pad, "", final ? "\n" : "");
                last_len = len;
            } else {
                fprintf(stderr, "%s %s\n", id, line);
            }
            fflush(stderr);
            last_print = now;
        }
        if (final) {
            int rc = j->state == PROTO_STATE_DONE ? EXIT_OKAY : EXIT_ENDED;
            if (!quiet)
                fprintf(stderr, "job %s %s%s%s\n", id, proto_state_name(j->state), j->message[0] ? ": " : "",
                        j->message);
            proto_msg_free(&rep);
            return rc;
        }
        proto_msg_free(&rep);
        struct timespec sl = {(time_t)interval, (long)(fmod(interval, 1.0) * 1e9)};
        while (nanosleep(&sl, &sl) != 0 && errno == EINTR)
            ;
    }
}

/* --------------------------------------------------------------- verbs */

static void print_result_summary(const proto_msg *m)
{
    const proto_result_summary *r = &m->result;
    char nlar[32], ntot[32], steps[32], wall[32];
    thousands(nlar, sizeof nlar, r->n_largest);
    thousands(ntot, sizeof ntot, r->n_total);
    thousands(steps, sizeof steps, r->steps);
    printf("job           %s\n", m->job);
    printf("outcome       %s (N_lar %s of %s, f_gro %.6g)\n", proto_outcome_name(r->outcome), nlar, ntot, r->f_gro);
    printf("fragments     %" PRId64 "", r->n_fragments);
    for (size_t i = 0; i < r->n_fragment_sizes && i < 5; i++)
        printf("%s%" PRId64, i == 0 ? " (sizes " : ", ", r->fragments[i]);
    printf("%s\n", r->n_fragment_sizes == 0 ? "" : (r->n_fragment_sizes > 5 ? ", ...)" : ")"));
    printf("stopped       at t = %.6g s after %s steps\n", r->time, steps);
    double scale = proto_energy_scale(&r->energy_initial, &r->energy_final);
    if (scale > 0)
        printf("energy drift  %.4g J (%.3g of the run's largest energy scale, %.4g J)\n", r->energy_drift,
               r->energy_drift / scale, scale);
    else
        printf("energy drift  %.4g J\n", r->energy_drift);
    printf("wall time     %s\n", proto_format_duration(wall, sizeof wall, r->wall_seconds));
}

static int verb_result(const args *a)
{
    const char *id = a->operand[0];
    dustclient *c;
    int rc = connect_client(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = a->diagnostics ? dustclient_result_diagnostics(c, id, &rep, err, sizeof err)
                                          : dustclient_result(c, id, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = report(a->verb, st, &rep, err);
        if (st == DUSTCLIENT_ESERVER && rep.code == PROTO_E_CONFLICT)
            rc = EXIT_ENDED;
    } else if (a->diagnostics) {
        if (rep.diagnostics_csv == NULL) {
            fprintf(stderr, "dustdem result: job '%s' has no diagnostics.csv (diagnostics off, or a daemon too old "
                            "to send it)\n", id);
            rc = EXIT_REFUSED;
        } else {
            fputs(rep.diagnostics_csv, stdout);
        }
    } else if (a->json) {
        fputs(rep.result_json, stdout);
        fputc('\n', stdout);
    } else {
        print_result_summary(&rep);
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

/* The file named by a verb's operand, and a client; an exit status. */
static int file_and_client(const args *a, char **text, size_t *len, dustclient **c)
{
    *text = read_file(a->verb, a->operand[0], len);
    if (*text == NULL)
        return EXIT_USAGE;
    int rc = connect_client(a->verb, c);
    if (rc != EXIT_OKAY) {
        free(*text);
        *text = NULL;
    }
    return rc;
}

static int verb_submit(const args *a)
{
    const char *path = a->operand[0];
    size_t len = 0;
    char *text;
    dustclient *c;
    int rc = file_and_client(a, &text, &len, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_submit(c, text, len, a->id, a->name, (int)a->priority, &rep, err, sizeof err);
    free(text);
    if (st != DUSTCLIENT_OK) {
        if (st == DUSTCLIENT_EINVAL)
            fprintf(stderr, "dustdem %s: %s: %s\n", a->verb, path, err);
        rc = st == DUSTCLIENT_EINVAL ? EXIT_USAGE : report(a->verb, st, &rep, err);
        proto_msg_free(&rep);
        dustclient_destroy(&c);
        return rc;
    }
    printf("%s\n", rep.job);
    fflush(stdout);
    fprintf(stderr, "dustdem submit: job %s %s (%s)\n", rep.job, rep.existing ? "already known" : "submitted",
            proto_state_name(rep.state));
    char job[PROTO_JOB_ID_MAX + 1];
    snprintf(job, sizeof job, "%s", rep.job);
    proto_msg_free(&rep);
    if (a->wait) {
        rc = watch_job(c, job, 1.0, false);
        if (rc == EXIT_OKAY) {
            st = dustclient_result(c, job, &rep, err, sizeof err);
            if (st == DUSTCLIENT_OK)
                print_result_summary(&rep);
            else
                rc = report(a->verb, st, &rep, err);
            proto_msg_free(&rep);
        }
    }
    dustclient_destroy(&c);
    return rc;
}

/* A verb of one request: connect, send it, print the reply (show, which
 * also handles --json) or report the failure, clean up. */
typedef dustclient_status (*request_fn)(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
typedef int (*show_fn)(const args *a, const proto_msg *rep);

static int one_request(const args *a, request_fn send, show_fn show)
{
    dustclient *c;
    int rc = connect_client(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = send(c, a, &rep, err, sizeof err);
    rc = st != DUSTCLIENT_OK ? report(a->verb, st, &rep, err) : show(a, &rep);
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

static dustclient_status send_status(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    return dustclient_status_of(c, a->n_operands > 0 ? a->operand[0] : NULL, rep, err, errlen);
}

static int show_status(const args *a, const proto_msg *rep)
{
    if (a->json)
        print_json(rep);
    else if (a->n_operands > 0 && rep->n_jobs == 1)
        print_job_detail(&rep->jobs[0]);
    else
        print_job_table(rep);
    return EXIT_OKAY;
}

static int verb_status(const args *a)
{
    return one_request(a, send_status, show_status);
}

static int verb_watch(const args *a)
{
    dustclient *c;
    int rc = connect_client(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    rc = watch_job(c, a->operand[0], isnan(a->interval) ? 1.0 : a->interval, false);
    dustclient_destroy(&c);
    return rc;
}

static dustclient_status send_cancel(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    return dustclient_cancel(c, a->operand[0], rep, err, errlen);
}

static int show_cancel(const args *a, const proto_msg *rep)
{
    (void)a;
    printf("%s %s\n", rep->job, proto_state_name(rep->state));
    return EXIT_OKAY;
}

static int verb_cancel(const args *a)
{
    return one_request(a, send_cancel, show_cancel);
}

static dustclient_status send_list(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    proto_msg req;
    proto_msg_init(&req, PROTO_OP_LIST, false);
    req.states = a->states;
    if (a->name != NULL)
        snprintf(req.name_prefix, sizeof req.name_prefix, "%s", a->name);
    if (a->limit > 0)
        req.limit = a->limit;
    dustclient_status st = dustclient_call(c, &req, rep, err, errlen);
    proto_msg_free(&req);
    return st;
}

static int show_list(const args *a, const proto_msg *rep)
{
    if (a->json)
        print_json(rep);
    else
        print_job_table(rep);
    return EXIT_OKAY;
}

static int verb_list(const args *a)
{
    return one_request(a, send_list, show_list);
}

static int verb_ping(const args *a)
{
    dustclient *c;
    int rc = connect_client(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    dustclient_status st = dustclient_ping(c, &rep, err, sizeof err);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ms = 1e3 * (double)(t1.tv_sec - t0.tv_sec) + 1e-6 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (st != DUSTCLIENT_OK) {
        rc = report(a->verb, st, &rep, err);
    } else if (a->json) {
        print_json(&rep);
    } else {
        char up[32];
        printf("dustdemd %s at %s (protocol %" PRId64 "), up %s, %.2f ms\n", rep.version, dustclient_endpoint(c),
               rep.protocol, proto_format_duration(up, sizeof up, rep.uptime), ms);
        printf("load: %" PRId64 " running, %" PRId64 " queued, %" PRId64 " jobs known; %" PRId64
               " worker(s), threads per job %s\n",
               rep.running, rep.queued, rep.jobs_total, rep.workers, rep.threads_per_job > 0 ? "fixed" : "auto");
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

static int verb_keygen(const args *a)
{
    const char *base = a->operand[0];
    char pub[64], err[1024];
    dustclient_status st = dustclient_keygen(base, pub, sizeof pub, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        fprintf(stderr, "dustdem keygen: %s\n", err);
        return EXIT_UNREACHABLE;
    }
    printf("%s.key (secret, keep it private) and %s.pub written; public key %s\n", base, base, pub);
    return EXIT_OKAY;
}

/* ------------------------------------------------------------ campaigns */

static int verb_campaign_submit(const args *a)
{
    const char *path = a->operand[0];
    size_t len = 0;
    char *text;
    dustclient *c;
    int rc = file_and_client(a, &text, &len, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = dustclient_campaign_submit(c, text, len, (int)a->priority, &rep, err, sizeof err);
    free(text);
    if (st == DUSTCLIENT_EINVAL) {
        fprintf(stderr, "dustdem %s: %s: %s\n", a->verb, path, err);
        rc = EXIT_USAGE;
    } else if (st != DUSTCLIENT_OK) {
        rc = report(a->verb, st, &rep, err);
    } else {
        printf("%s\n", rep.campaign);
        fflush(stdout);
        fprintf(stderr, "dustdem campaign submit: campaign %s %s: %" PRId64 " runs (%s)\n", rep.campaign,
                rep.existing ? "already known, nothing new created" : "submitted", rep.n_campaign_runs,
                proto_state_name(rep.state));
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

/* The reply's runs must be the campaign's, in its order. */
static bool runs_match(const proto_msg *m)
{
    const proto_campaign *d = m->definition;
    if (d == NULL || m->n_runs != d->n_runs)
        return false;
    for (size_t i = 0; i < m->n_runs; i++)
        if (strcmp(m->runs[i].job, d->runs[i].id) != 0)
            return false;
    return true;
}

static void print_campaign_status(const proto_msg *m)
{
    const proto_campaign *d = m->definition;
    int64_t n[PROTO_STATE_COUNT] = {0};
    for (size_t i = 0; i < m->n_runs; i++)
        n[m->runs[i].state]++;
    char when_s[48], label[96];
    printf("campaign %s  %s  submitted %s\n", m->campaign, proto_state_name(m->state),
           when(when_s, sizeof when_s, m->submitted));
    printf("%zu runs: %" PRId64 " done, %" PRId64 " running, %" PRId64 " queued, %" PRId64 " failed, %" PRId64
           " cancelled\n\n",
           m->n_runs, n[PROTO_STATE_DONE], n[PROTO_STATE_RUNNING], n[PROTO_STATE_QUEUED], n[PROTO_STATE_FAILED],
           n[PROTO_STATE_CANCELLED]);
    if (d->group_key >= 0)
        report_key_label(&d->keys[d->group_key], false, label, sizeof label);
    else
        snprintf(label, sizeof label, "runs");
    printf("%-12s %5s %5s %8s %7s %7s %10s   %s\n", label, "runs", "done", "running", "queued", "failed",
           "cancelled", "f_gro,mean so far (finished runs)");
    size_t groups = d->group_key >= 0 ? d->keys[d->group_key].n_values : 1;
    double *f = malloc((m->n_runs + 1) * sizeof *f);
    bool *stuck = malloc((m->n_runs + 1) * sizeof *stuck);
    for (size_t g = 0; f != NULL && stuck != NULL && g < groups; g++) {
        int64_t c[PROTO_STATE_COUNT] = {0}, total = 0;
        size_t k = 0;
        for (size_t i = 0; i < m->n_runs; i++) {
            size_t p = d->runs[i].point;
            if (d->group_key >= 0 && d->point_values[p * d->n_keys + (size_t)d->group_key] != g)
                continue;
            const proto_run_status *r = &m->runs[i];
            total++;
            c[r->state]++;
            if (r->state == PROTO_STATE_DONE && !isnan(r->f_gro)) {
                f[k] = r->f_gro;
                stuck[k++] = strcmp(r->outcome, "sticking") == 0;
            }
        }
        report_stats st;
        report_stats_compute(f, stuck, k, &st);
        char v[64] = "all", fg[96] = "--";
        if (d->group_key >= 0) {
            double x = d->keys[d->group_key].numbers[g];
            if (!isnan(x))
                proto_json_format_double(v, sizeof v, x);
            else
                snprintf(v, sizeof v, "%s", d->keys[d->group_key].values[g]);
        }
        if (k >= 2)
            snprintf(fg, sizeof fg, "%.3f +- %.3f (%zu)", st.mean, st.se, k);
        else if (k == 1)
            snprintf(fg, sizeof fg, "%.3f (1)", st.mean);
        printf("%-12s %5" PRId64 " %5" PRId64 " %8" PRId64 " %7" PRId64 " %7" PRId64 " %10" PRId64 "   %s\n", v,
               total, c[PROTO_STATE_DONE], c[PROTO_STATE_RUNNING], c[PROTO_STATE_QUEUED], c[PROTO_STATE_FAILED],
               c[PROTO_STATE_CANCELLED], fg);
    }
    free(f);
    free(stuck);
    char eta[32], left[32];
    if (isnan(m->cost_per_particle_step))
        printf("\nETA          -- (no job has finished on this server yet: the cost model is not calibrated)\n");
    else
        printf("\nETA          %s: %s of work left over %" PRId64 " worker%s (cost model: %.3g s per particle-step, "
               "from %" PRId64 " job%s done on this server)\n",
               proto_format_duration(eta, sizeof eta, m->eta_s), proto_format_duration(left, sizeof left, m->remaining_s),
               m->workers, m->workers == 1 ? "" : "s", m->cost_per_particle_step, m->calibrated_on,
               m->calibrated_on == 1 ? "" : "s");
}

static dustclient_status send_campaign_status(dustclient *c, const args *a, proto_msg *rep, char *err,
                                              size_t errlen)
{
    dustclient_status st = dustclient_campaign_status(c, a->operand[0], rep, err, errlen);
    if (st == DUSTCLIENT_OK && !runs_match(rep)) {
        snprintf(err, errlen, "the daemon's runs are not those of the campaign's definition");
        return DUSTCLIENT_EPROTO;
    }
    return st;
}

static int show_campaign_status(const args *a, const proto_msg *rep)
{
    if (a->json)
        print_json(rep);
    else
        print_campaign_status(rep);
    return EXIT_OKAY;
}

static int verb_campaign_status(const args *a)
{
    return one_request(a, send_campaign_status, show_campaign_status);
}

static int verb_campaign_report(const args *a)
{
    dustclient *c;
    int rc = connect_client(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = send_campaign_status(c, a, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = report(a->verb, st, &rep, err);
        proto_msg_free(&rep);
        dustclient_destroy(&c);
        return rc;
    }
    size_t n = rep.n_runs, done = 0;
    report_run *runs = calloc(n + 1, sizeof *runs);
    char **texts = calloc(n + 1, sizeof *texts);
    if (runs == NULL || texts == NULL) {
        fprintf(stderr, "dustdem %s: out of memory\n", a->verb);
        rc = EXIT_UNREACHABLE;
    }
    for (size_t i = 0; rc == EXIT_OKAY && i < n; i++) {
        runs[i].state = proto_state_name(rep.runs[i].state);
        if (rep.runs[i].state != PROTO_STATE_DONE)
            continue;
        proto_msg res;
        st = dustclient_result(c, rep.runs[i].job, &res, err, sizeof err);
        if (st != DUSTCLIENT_OK) {
            rc = report(a->verb, st, &res, err);
        } else {
            texts[i] = res.result_json; /* taken from the reply */
            res.result_json = NULL;
            runs[i].result_json = texts[i];
            runs[i].result_len = strlen(texts[i]);
            done++;
        }
        proto_msg_free(&res);
    }
    if (rc == EXIT_OKAY) {
        report_options o = report_options_default();
        o.figures = !a->no_figures;
        report_status rs = report_write(rep.definition, runs, a->out, &o, err, sizeof err);
        if (rs == REPORT_OK || rs == REPORT_ENOPLOT)
            printf("campaign %s: %zu of %zu runs finished; report in %s (report.md, runs.csv, summary.csv%s)\n",
                   rep.campaign, done, n, a->out,
                   rs == REPORT_OK && o.figures ? ", f_gro_vs_v.png, f_gro_mean_vs_R.png" : "");
        if (rs != REPORT_OK) {
            fprintf(stderr, "dustdem %s: %s\n", a->verb, err);
            rc = EXIT_UNREACHABLE;
        }
    }
    for (size_t i = 0; texts != NULL && i < n; i++)
        free(texts[i]);
    free(texts);
    free(runs);
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

static dustclient_status send_campaign_list(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    (void)a;
    return dustclient_campaign_list(c, rep, err, errlen);
}

static int show_campaign_list(const args *a, const proto_msg *rep)
{
    if (a->json) {
        print_json(rep);
        return EXIT_OKAY;
    }
    printf("%-24s %-9s %6s %6s %8s %7s %7s %10s  %s\n", "CAMPAIGN", "STATE", "RUNS", "DONE", "RUNNING", "QUEUED",
           "FAILED", "CANCELLED", "SUBMITTED");
    for (size_t i = 0; i < rep->n_campaigns; i++) {
        const proto_campaign_summary *x = &rep->campaigns[i];
        char w[48];
        printf("%-24s %-9s %6" PRId64 " %6" PRId64 " %8" PRId64 " %7" PRId64 " %7" PRId64 " %10" PRId64 "  %s\n",
               x->campaign, proto_state_name(x->state), x->runs, x->done, x->running, x->queued, x->failed,
               x->cancelled, when(w, sizeof w, x->submitted));
    }
    return EXIT_OKAY;
}

static int verb_campaign_list(const args *a)
{
    return one_request(a, send_campaign_list, show_campaign_list);
}

static dustclient_status send_campaign_cancel(dustclient *c, const args *a, proto_msg *rep, char *err,
                                              size_t errlen)
{
    return dustclient_campaign_cancel(c, a->operand[0], rep, err, errlen);
}

static int show_campaign_cancel(const args *a, const proto_msg *rep)
{
    (void)a;
    printf("%s %s (%" PRId64 " of %" PRId64 " runs cancelled)\n", rep->campaign, proto_state_name(rep->state),
           rep->cancelled, rep->n_campaign_runs);
    return EXIT_OKAY;
}

static int verb_campaign_cancel(const args *a)
{
    return one_request(a, send_campaign_cancel, show_campaign_cancel);
}

/* --------------------------------------------------- the command line */

typedef enum opt_kind {
    OPT_FLAG,    /* no value: sets a bool */
    OPT_TEXT,    /* a string (kept as the argv pointer) */
    OPT_INT,     /* an integer in [min, max], long */
    OPT_SECONDS, /* a number of seconds in [min, max], double */
    OPT_STATES   /* a comma-separated list of job states, a bit set */
} opt_kind;

typedef struct opt {
    const char *name; /* "--priority" */
    opt_kind kind;
    double min, max;
    size_t off;       /* member of args (verb options) or globals (global options) */
    const char *meta; /* the value's placeholder in usage lines */
    const char *env;  /* global options: the environment variable; NULL none */
} opt;

#define A(m) offsetof(args, m)

static const opt verb_options[] = {
    {"--json", OPT_FLAG, 0, 0, A(json), "", NULL},
    {"--diagnostics", OPT_FLAG, 0, 0, A(diagnostics), "", NULL},
    {"--wait", OPT_FLAG, 0, 0, A(wait), "", NULL},
    {"--name", OPT_TEXT, 0, 0, A(name), "N", NULL},
    {"--id", OPT_TEXT, 0, 0, A(id), "ID", NULL},
    {"--priority", OPT_INT, PROTO_PRIORITY_MIN, PROTO_PRIORITY_MAX, A(priority), "P", NULL},
    {"--interval", OPT_SECONDS, 0.05, 3600, A(interval), "S", NULL},
    {"--state", OPT_STATES, 0, 0, A(states), "S,...", NULL},
    {"--limit", OPT_INT, 1, PROTO_MAX_JOBS, A(limit), "N", NULL},
    {"--out", OPT_TEXT, 0, 0, A(out), "DIR", NULL},
    {"--no-figures", OPT_FLAG, 0, 0, A(no_figures), "", NULL},
};

/* The global options, parsed into these (then copied into g_opts). */
typedef struct globals {
    const char *endpoint, *server_key, *key;
    double timeout;  /* NaN: the library's default */
    long retries;    /* -1: the library's default */
} globals;

#define G(m) offsetof(globals, m)

static const opt global_options[] = {
    {"--endpoint", OPT_TEXT, 0, 0, G(endpoint), "E", "DUSTDEM_ENDPOINT"},
    {"--timeout", OPT_SECONDS, 0.01, 3600, G(timeout), "S", "DUSTDEM_TIMEOUT"},
    {"--retries", OPT_INT, 0, 100, G(retries), "N", "DUSTDEM_RETRIES"},
    {"--server-key", OPT_TEXT, 0, 0, G(server_key), "F", "DUSTDEM_SERVER_KEY"},
    {"--key", OPT_TEXT, 0, 0, G(key), "F", "DUSTDEM_KEY"},
};

#define N_VERB_OPTIONS (sizeof verb_options / sizeof verb_options[0])
#define N_GLOBAL_OPTIONS (sizeof global_options / sizeof global_options[0])

typedef struct verb {
    const char *name;
    int (*run)(const args *a);
    const char *operands;  /* usage text of the operands, e.g. "SCENE.json" or "[ID]" */
    int min_operands, max_operands;
    const char *options;   /* the options it takes, space-separated; "!--out": a required one */
    const char *summary;
} verb;

static const verb verbs[] = {
    {"submit", verb_submit, "SCENE.json", 1, 1, "--name --priority --id --wait", "queue a job, print its id"},
    {"status", verb_status, "[ID]", 0, 1, "--json", "one job in detail, or a table of all"},
    {"watch", verb_watch, "ID", 1, 1, "--interval", "a live progress bar until the job ends"},
    {"result", verb_result, "ID", 1, 1, "--json --diagnostics",
     "the result (--json: the job's result.json; --diagnostics: its diagnostics.csv)"},
    {"cancel", verb_cancel, "ID", 1, 1, "", "cancel a queued or running job"},
    {"list", verb_list, "", 0, 0, "--state --name --limit --json", "jobs, newest first (--name: a name prefix)"},
    {"ping", verb_ping, "", 0, 0, "--json", "is the daemon there, and how loaded"},
    {"keygen", verb_keygen, "NAME", 1, 1, "", "a CURVE key pair, NAME.key and NAME.pub"},
    {"campaign submit", verb_campaign_submit, "FILE.json", 1, 1, "--priority",
     "queue a campaign (one job per run), print its id; the same file again changes nothing"},
    {"campaign status", verb_campaign_status, "ID", 1, 1, "--json",
     "runs done, running, queued and failed per group, f_gro,mean so far, ETA"},
    {"campaign report", verb_campaign_report, "ID", 1, 1, "!--out --no-figures",
     "runs.csv, summary.csv, report.md and the figures into DIR (finished runs so far)"},
    {"campaign list", verb_campaign_list, "", 0, 0, "--json", "every campaign, newest first"},
    {"campaign cancel", verb_campaign_cancel, "ID", 1, 1, "", "cancel every queued or running job of a campaign"},
};

#define N_VERBS (sizeof verbs / sizeof verbs[0])

/* Whether v takes option `name`; *required (may be NULL) whether it must be given. */
static bool verb_option(const verb *v, const char *name, bool *required)
{
    size_t n = strlen(name);
    for (const char *p = v->options; (p = strstr(p, name)) != NULL; p += n) {
        bool bang = p > v->options && p[-1] == '!';
        const char *start = bang ? p - 1 : p;
        if ((start == v->options || start[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) {
            if (required != NULL)
                *required = bang;
            return true;
        }
    }
    return false;
}

static bool verb_takes(const verb *v, const char *name)
{
    return verb_option(v, name, NULL);
}

/* "[--name N] [--priority P]" for a verb. */
static void option_usage(char *buf, size_t cap, const verb *v)
{
    size_t n = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < N_VERB_OPTIONS && n < cap; i++) {
        bool required = false;
        if (!verb_option(v, verb_options[i].name, &required))
            continue;
        int w = snprintf(buf + n, cap - n, required ? " %s%s%s" : " [%s%s%s]", verb_options[i].name,
                         verb_options[i].meta[0] ? " " : "", verb_options[i].meta);
        n += w > 0 ? (size_t)w : 0;
    }
}

static void verb_usage(FILE *f, const verb *v)
{
    char o[256];
    option_usage(o, sizeof o, v);
    fprintf(f, "usage: dustdem %s%s%s%s\n", v->name, v->operands[0] ? " " : "", v->operands, o);
}

/* Stores one option's value; false (message printed) when it is bad.
 * `who` prefixes the message ("dustdem submit", or the variable name). */
static bool set_option(const opt *o, void *base, const char *val, const char *who)
{
    char *at = (char *)base + o->off;
    switch (o->kind) {
    case OPT_FLAG:
        *(bool *)(void *)at = true;
        return true;
    case OPT_TEXT:
        memcpy(at, &val, sizeof val);
        return true;
    case OPT_INT:
    case OPT_SECONDS: {
        char *end = NULL;
        errno = 0;
        double v = strtod(val, &end);
        bool whole = o->kind == OPT_SECONDS || v == floor(v);
        if (errno != 0 || end == val || *end != '\0' || !isfinite(v) || !whole || v < o->min || v > o->max) {
            fprintf(stderr, "%s: %s must be %s in [%g, %g], got '%s'\n", who, o->name,
                    o->kind == OPT_INT ? "an integer" : "a number of seconds", o->min, o->max, val);
            return false;
        }
        if (o->kind == OPT_INT) {
            long iv = (long)v;
            memcpy(at, &iv, sizeof iv);
        } else {
            memcpy(at, &v, sizeof v);
        }
        return true;
    }
    case OPT_STATES: {
        unsigned mask = 0;
        char buf[128];
        snprintf(buf, sizeof buf, "%s", val);
        for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok != NULL; tok = strtok_r(NULL, ",", &save)) {
            proto_job_state s;
            if (!proto_state_parse(tok, &s)) {
                fprintf(stderr, "%s: unknown state '%s' (queued, running, done, failed, cancelled)\n", who, tok);
                return false;
            }
            mask |= 1u << s;
        }
        memcpy(at, &mask, sizeof mask);
        return true;
    }
    }
    return false;
}

/* The option row of table for argv[*i] ("--name V" or "--name=V"); sets
 * *val (advancing *i for a separate value).  NULL when no row matches;
 * *bad when a row matched but its value is missing (message printed). */
static const opt *match_option(const opt *table, size_t n, int argc, char **argv, int *i, const char **val, bool *bad,
                               const char *who)
{
    const char *a = argv[*i];
    for (size_t k = 0; k < n; k++) {
        size_t len = strlen(table[k].name);
        if (strncmp(a, table[k].name, len) != 0 || (a[len] != '\0' && a[len] != '='))
            continue;
        if (table[k].kind == OPT_FLAG) {
            if (a[len] == '=') {
                fprintf(stderr, "%s: %s takes no value\n", who, table[k].name);
                *bad = true;
                return &table[k];
            }
            *val = "";
        } else if (a[len] == '=') {
            *val = a + len + 1;
        } else if (*i + 1 < argc) {
            *val = argv[++*i];
        } else {
            fprintf(stderr, "%s: %s needs a value\n", who, table[k].name);
            *bad = true;
        }
        return &table[k];
    }
    return NULL;
}

/* Parses a verb's arguments (argv[0] is the verb's last word); returns
 * EXIT_OKAY, EXIT_USAGE, or -1 after --help. */
static int parse_verb(const verb *v, int argc, char **argv, args *a)
{
    memset(a, 0, sizeof *a);
    a->verb = v->name;
    a->interval = NAN;
    char who[64];
    snprintf(who, sizeof who, "dustdem %s", v->name);
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        if (strcmp(s, "--help") == 0 || strcmp(s, "-h") == 0) {
            verb_usage(stdout, v);
            printf("%s\n", v->summary);
            return -1;
        }
        if (s[0] == '-' && s[1] != '\0') {
            const char *val = NULL;
            bool bad = false;
            const opt *o = match_option(verb_options, N_VERB_OPTIONS, argc, argv, &i, &val, &bad, who);
            if (o == NULL || !verb_takes(v, o->name)) {
                fprintf(stderr, "%s: unknown option '%s'\n", who, s);
                verb_usage(stderr, v);
                return EXIT_USAGE;
            }
            if (bad || !set_option(o, a, val, who))
                return EXIT_USAGE;
            continue;
        }
        if (a->n_operands >= v->max_operands) {
            fprintf(stderr, "%s: unexpected argument '%s'\n", who, s);
            verb_usage(stderr, v);
            return EXIT_USAGE;
        }
        a->operand[a->n_operands++] = s;
    }
    if (a->n_operands < v->min_operands) {
        verb_usage(stderr, v);
        return EXIT_USAGE;
    }
    for (size_t i = 0; i < N_VERB_OPTIONS; i++) {
        bool required = false;
        const char *val = NULL;
        if (verb_options[i].kind != OPT_TEXT || !verb_option(v, verb_options[i].name, &required) || !required)
            continue;
        memcpy(&val, (const char *)a + verb_options[i].off, sizeof val);
        if (val == NULL) {
            fprintf(stderr, "%s: %s %s is required\n", who, verb_options[i].name, verb_options[i].meta);
            verb_usage(stderr, v);
            return EXIT_USAGE;
        }
    }
    return EXIT_OKAY;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: dustdem [--endpoint E] [--timeout S] [--retries N] [--server-key F --key F] VERB [ARGS]\n"
               "       dustdem VERB --help\n\nverbs:\n");
    for (size_t i = 0; i < N_VERBS; i++) {
        char o[256], head[320];
        option_usage(o, sizeof o, &verbs[i]);
        snprintf(head, sizeof head, "%s%s%s%s", verbs[i].name, verbs[i].operands[0] ? " " : "", verbs[i].operands, o);
        fprintf(f, "  %s\n      %s\n", head, verbs[i].summary);
    }
    fprintf(f, "\nenvironment: DUSTDEM_ENDPOINT (default %s), DUSTDEM_TIMEOUT (s per try, default 3),\n"
               "DUSTDEM_RETRIES (default 2), DUSTDEM_SERVER_KEY, DUSTDEM_KEY (CURVE key files)\n"
               "exit status: 0 ok, 1 unreachable or system error, 2 usage or bad scene, 3 refused by the daemon,\n"
               "4 job not finished, 5 job failed or cancelled\n",
            DUSTCLIENT_DEFAULT_ENDPOINT);
}

/* The global options: environment first, then the command line up to the
 * verb.  Returns the index of the verb, -1 after --help/--version, or -2
 * on a usage error. */
static int parse_globals(int argc, char **argv, globals *g)
{
    memset(g, 0, sizeof *g);
    g->timeout = NAN;
    g->retries = -1;
    for (size_t k = 0; k < N_GLOBAL_OPTIONS; k++) {
        const char *e = getenv(global_options[k].env);
        if (e != NULL && e[0] != '\0' && !set_option(&global_options[k], g, e, global_options[k].env))
            return -2;
    }
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return -1;
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("dustdem %s (protocol %d)\n", proto_program_version(), PROTO_VERSION);
            return -1;
        }
        const char *val = NULL;
        bool bad = false;
        const opt *o = match_option(global_options, N_GLOBAL_OPTIONS, argc, argv, &i, &val, &bad, "dustdem");
        if (o == NULL) {
            fprintf(stderr, "dustdem: unknown option '%s'\n", argv[i]);
            usage(stderr);
            return -2;
        }
        if (bad || !set_option(o, g, val, "dustdem"))
            return -2;
    }
    return i;
}

int main(int argc, char **argv)
{
    globals g;
    int i = parse_globals(argc, argv, &g);
    if (i == -1)
        return EXIT_OKAY;
    if (i < 0)
        return EXIT_USAGE;
    g_opts = dustclient_options_default();
    g_opts.endpoint = g.endpoint;
    g_opts.server_key = g.server_key;
    g_opts.client_key = g.key;
    if (!isnan(g.timeout))
        g_opts.timeout_ms = (int)ceil(g.timeout * 1000.0);
    if (g.retries >= 0)
        g_opts.retries = (int)g.retries;
    if (i >= argc) {
        usage(stderr);
        return EXIT_USAGE;
    }
    for (size_t k = 0; k < N_VERBS; k++) {
        /* "campaign submit": two words, argv from the second on */
        const char *name = verbs[k].name, *sp = strchr(name, ' ');
        int at = i;
        if (sp == NULL ? strcmp(argv[i], name) != 0
                       : (strncmp(argv[i], name, (size_t)(sp - name)) != 0 || argv[i][sp - name] != '\0' ||
                          i + 1 >= argc || strcmp(argv[i + 1], sp + 1) != 0))
            continue;
        at += sp != NULL;
        args a;
        int rc = parse_verb(&verbs[k], argc - at, argv + at, &a);
        if (rc < 0)
            return EXIT_OKAY;
        return rc != EXIT_OKAY ? rc : verbs[k].run(&a);
    }
    if (strcmp(argv[i], "campaign") == 0) {
        if (i + 1 < argc)
            fprintf(stderr, "dustdem campaign: unknown sub-verb '%s'\n", argv[i + 1]);
        for (size_t k = 0; k < N_VERBS; k++)
            if (strncmp(verbs[k].name, "campaign ", 9) == 0)
                verb_usage(stderr, &verbs[k]);
        return EXIT_USAGE;
    }
    fprintf(stderr, "dustdem: unknown verb '%s'\n", argv[i]);
    usage(stderr);
    return EXIT_USAGE;
}
