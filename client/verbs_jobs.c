/*
 * verbs_jobs.c -- dustdem's job verbs: submit (and --wait), status, watch,
 * result, cancel, list, ping, keygen.  The verbs of one request are a
 * request (send_*) and a printer of its reply (show_*) that the table
 * `verbs` (options.c) names and one_request (main.c) runs; the others are
 * functions of their own (verb_*).  Declared in cli.h.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "json.h"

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
            int rc = dustdem_report("watch", st, &rep, err);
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
            dustdem_progress_text(line, sizeof line, j);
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

int verb_result(const args *a)
{
    const char *id = a->operand[0];
    dustclient *c;
    int rc = dustdem_connect(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = a->diagnostics ? dustclient_result_diagnostics(c, id, &rep, err, sizeof err)
                                          : dustclient_result(c, id, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = dustdem_report(a->verb, st, &rep, err);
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

int verb_submit(const args *a)
{
    const char *path = a->operand[0];
    size_t len = 0;
    char *text;
    dustclient *c;
    int rc = dustdem_file_and_client(a, &text, &len, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_submit(c, text, len, a->id, a->name, (int)a->priority, &rep, err, sizeof err);
    free(text);
    if (st != DUSTCLIENT_OK) {
        if (st == DUSTCLIENT_EINVAL)
            fprintf(stderr, "dustdem %s: %s: %s\n", a->verb, path, err);
        rc = st == DUSTCLIENT_EINVAL ? EXIT_USAGE : dustdem_report(a->verb, st, &rep, err);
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
                rc = dustdem_report(a->verb, st, &rep, err);
            proto_msg_free(&rep);
        }
    }
    dustclient_destroy(&c);
    return rc;
}

dustclient_status send_status(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    return dustclient_status_of(c, a->n_operands > 0 ? a->operand[0] : NULL, rep, err, errlen);
}

int show_status(const args *a, const proto_msg *rep)
{
    if (a->json)
        dustdem_print_json(rep);
    else if (a->n_operands > 0 && rep->n_jobs == 1)
        print_job_detail(&rep->jobs[0]);
    else
        print_job_table(rep);
    return EXIT_OKAY;
}

int verb_watch(const args *a)
{
    dustclient *c;
    int rc = dustdem_connect(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    rc = watch_job(c, a->operand[0], isnan(a->interval) ? 1.0 : a->interval, false);
    dustclient_destroy(&c);
    return rc;
}

dustclient_status send_cancel(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    return dustclient_cancel(c, a->operand[0], rep, err, errlen);
}

int show_cancel(const args *a, const proto_msg *rep)
{
    (void)a;
    printf("%s %s\n", rep->job, proto_state_name(rep->state));
    return EXIT_OKAY;
}

dustclient_status send_list(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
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

int show_list(const args *a, const proto_msg *rep)
{
    if (a->json)
        dustdem_print_json(rep);
    else
        print_job_table(rep);
    return EXIT_OKAY;
}

int verb_ping(const args *a)
{
    dustclient *c;
    int rc = dustdem_connect(a->verb, &c);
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
        rc = dustdem_report(a->verb, st, &rep, err);
    } else if (a->json) {
        dustdem_print_json(&rep);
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

int verb_keygen(const args *a)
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
