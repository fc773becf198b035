/*
 * main.c -- dustdem: the command line of the job server (library:
 * client.h; protocol: proto/PROTOCOL.md).
 *
 *   dustdem [GLOBAL OPTIONS] VERB [ARGS]
 *     submit SCENE.json [--name N] [--priority P] [--id ID] [--wait]
 *     status [ID] [--json]        watch ID [--interval S]
 *     result ID [--json]          cancel ID
 *     list [--state S,...] [--name PREFIX] [--limit N] [--json]
 *     ping [--json]               keygen NAME
 *   global options (before the verb), each also an environment variable:
 *     --endpoint E     DUSTDEM_ENDPOINT    (default tcp://127.0.0.1:5601)
 *     --timeout S      DUSTDEM_TIMEOUT     seconds per try (default 3)
 *     --retries N      DUSTDEM_RETRIES     tries after the first (default 2)
 *     --server-key F   DUSTDEM_SERVER_KEY  CURVE: the daemon's public key file
 *     --key F          DUSTDEM_KEY         CURVE: this client's secret key file
 *
 * Output: results and tables on stdout; progress (watch, --wait) on stderr,
 * in place on a terminal, a line every two seconds otherwise.  `submit`
 * prints the job id alone on the first line.  `--json` prints what the
 * daemon sent: for `result` exactly the job's result.json (the same keys
 * and bytes as `dustdemd run` writes, wall_seconds aside).
 *
 * Exit status: 0 ok; 1 the daemon is unreachable or a system error; 2 usage
 * error or a bad scene file (nothing sent); 3 the daemon refused the
 * request; 4 the job has not finished (result); 5 the job ended failed or
 * cancelled (watch, submit --wait, result).
 *
 * Layout: exit codes and shared state; formatting helpers; one function per
 * verb; the verb table; main (global options, then the verb).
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

#include "client.h"
#include "dust.h"
#include "json.h"
#include "messages.h"
#include "scene.h"

enum { EXIT_OKAY = 0, EXIT_UNREACHABLE = 1, EXIT_USAGE = 2, EXIT_REFUSED = 3, EXIT_UNFINISHED = 4, EXIT_ENDED = 5 };

#define SCENE_MAX_BYTES (1u << 20)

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

/* "running  41.7%  step 12,510/30,000  1,820 steps/s  ETA 2m41s  N_lar 800" */
static void progress_text(char *buf, size_t cap, const proto_job_status *j)
{
    char step[32], maxs[32], rate[32] = "--", eta[32], nlar[32];
    thousands(step, sizeof step, j->step);
    count_or_dash(maxs, sizeof maxs, j->max_steps);
    if (!isnan(j->steps_per_s))
        thousands(rate, sizeof rate, (int64_t)llround(j->steps_per_s));
    proto_format_duration(eta, sizeof eta, j->eta_s);
    count_or_dash(nlar, sizeof nlar, j->n_largest);
    snprintf(buf, cap, "%-9s %5.1f%%  step %s/%s  %s steps/s  ETA %s  N_lar %s", proto_state_name(j->state),
             100.0 * j->fraction, step, maxs, rate, eta, nlar);
}

static void print_job_table(const proto_msg *m)
{
    printf("%-24s %-9s %6s %14s %10s %8s %8s  %s\n", "JOB", "STATE", "DONE", "STEP", "STEPS/S", "ETA", "N_LAR",
           "NAME");
    for (size_t i = 0; i < m->n_jobs; i++) {
        const proto_job_status *j = &m->jobs[i];
        char step[32], rate[32] = "--", eta[32], nlar[32];
        thousands(step, sizeof step, j->step);
        if (!isnan(j->steps_per_s))
            thousands(rate, sizeof rate, (int64_t)llround(j->steps_per_s));
        proto_format_duration(eta, sizeof eta, j->eta_s);
        count_or_dash(nlar, sizeof nlar, j->n_largest);
        printf("%-24s %-9s %5.1f%% %14s %10s %8s %8s  %s\n", j->job, proto_state_name(j->state), 100.0 * j->fraction,
               step, rate, eta, nlar, j->name);
    }
    if (m->more > 0)
        printf("(%" PRId64 " more)\n", m->more);
}

static void print_job_detail(const proto_job_status *j)
{
    char line[256], a[48], b[48], c[48];
    progress_text(line, sizeof line, j);
    printf("job          %s%s%s%s\n", j->job, j->name[0] ? "  (name \"" : "", j->name, j->name[0] ? "\")" : "");
    printf("state        %s\n", line);
    printf("particles    %s   contacts %s   priority %" PRId64 "\n", count_or_dash(a, sizeof a, j->n_particles),
           thousands(b, sizeof b, j->contacts), j->priority);
    printf("time         %.6g s of %.6g s\n", j->time, j->max_time);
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

/* Reads a whole file (bounded). */
static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fprintf(stderr, "dustdem submit: cannot open %s: %s\n", path, strerror(errno));
        return NULL;
    }
    char *buf = malloc(SCENE_MAX_BYTES + 1);
    size_t n = buf != NULL ? fread(buf, 1, SCENE_MAX_BYTES + 1, f) : 0;
    bool bad = ferror(f) != 0;
    fclose(f);
    if (buf == NULL || bad || n > SCENE_MAX_BYTES) {
        fprintf(stderr, "dustdem submit: cannot read %s%s\n", path, n > SCENE_MAX_BYTES ? " (larger than 1 MiB)" : "");
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

/* Value of "--opt V" / "--opt=V" at argv[*i], advancing *i; NULL if argv[*i]
 * is not that option.  *missing is set when the value is absent. */
static const char *opt_value(int argc, char **argv, int *i, const char *opt, bool *missing)
{
    size_t n = strlen(opt);
    const char *a = argv[*i];
    if (strncmp(a, opt, n) != 0)
        return NULL;
    if (a[n] == '=')
        return a + n + 1;
    if (a[n] != '\0')
        return NULL;
    if (*i + 1 >= argc) {
        *missing = true;
        return NULL;
    }
    return argv[++*i];
}

static bool parse_int(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi)
        return false;
    *out = v;
    return true;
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
            char line[256], bar[32];
            int filled = (int)floor(20.0 * j->fraction + 1e-9);
            filled = filled < 0 ? 0 : (filled > 20 ? 20 : filled);
            for (int k = 0; k < 20; k++)
                bar[k] = k < filled ? '#' : '.';
            bar[20] = '\0';
            progress_text(line, sizeof line, j);
            if (tty) {
                char full[320];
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
    printf("outcome       %s (N_lar %s of %s, f_gro %.6g)\n", dust_outcome_name(r->outcome), nlar, ntot, r->f_gro);
    printf("fragments     %" PRId64 "", r->n_fragments);
    for (size_t i = 0; i < r->n_fragment_sizes && i < 5; i++)
        printf("%s%" PRId64, i == 0 ? " (sizes " : ", ", r->fragments[i]);
    printf("%s\n", r->n_fragment_sizes == 0 ? "" : (r->n_fragment_sizes > 5 ? ", ...)" : ")"));
    printf("stopped       at t = %.6g s after %s steps\n", r->time, steps);
    printf("energy drift  %.4g J\n", r->energy_drift);
    printf("wall time     %s\n", proto_format_duration(wall, sizeof wall, r->wall_seconds));
}

static int verb_result(int argc, char **argv)
{
    const char *id = NULL;
    bool json = false;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0)
            json = true;
        else if (argv[i][0] == '-') {
            fprintf(stderr, "dustdem result: unknown option '%s'\n", argv[i]);
            return EXIT_USAGE;
        } else if (id == NULL)
            id = argv[i];
        else {
            fprintf(stderr, "dustdem result: one job id only\n");
            return EXIT_USAGE;
        }
    }
    if (id == NULL) {
        fprintf(stderr, "usage: dustdem result ID [--json]\n");
        return EXIT_USAGE;
    }
    dustclient *c;
    int rc = connect_client("result", &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_result(c, id, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = report("result", st, &rep, err);
        if (st == DUSTCLIENT_ESERVER && rep.code == PROTO_E_CONFLICT)
            rc = EXIT_ENDED;
    } else if (json) {
        fputs(rep.result_json, stdout);
        fputc('\n', stdout);
    } else {
        print_result_summary(&rep);
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

static int verb_submit(int argc, char **argv)
{
    const char *path = NULL, *name = NULL, *id = NULL;
    long priority = 0;
    bool wait = false;
    for (int i = 1; i < argc; i++) {
        bool missing = false;
        const char *v;
        if (strcmp(argv[i], "--wait") == 0)
            wait = true;
        else if ((v = opt_value(argc, argv, &i, "--name", &missing)) != NULL)
            name = v;
        else if ((v = opt_value(argc, argv, &i, "--id", &missing)) != NULL)
            id = v;
        else if ((v = opt_value(argc, argv, &i, "--priority", &missing)) != NULL) {
            if (!parse_int(v, PROTO_PRIORITY_MIN, PROTO_PRIORITY_MAX, &priority)) {
                fprintf(stderr, "dustdem submit: --priority must be an integer in [-100, 100], got '%s'\n", v);
                return EXIT_USAGE;
            }
        } else if (missing) {
            fprintf(stderr, "dustdem submit: %s needs a value\n", argv[i]);
            return EXIT_USAGE;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "dustdem submit: unknown option '%s'\n", argv[i]);
            return EXIT_USAGE;
        } else if (path == NULL)
            path = argv[i];
        else {
            fprintf(stderr, "dustdem submit: one scene file only\n");
            return EXIT_USAGE;
        }
    }
    if (path == NULL) {
        fprintf(stderr, "usage: dustdem submit SCENE.json [--name N] [--priority P] [--id ID] [--wait]\n");
        return EXIT_USAGE;
    }
    size_t len = 0;
    char *text = read_file(path, &len);
    if (text == NULL)
        return EXIT_USAGE;
    dustclient *c;
    int rc = connect_client("submit", &c);
    if (rc != EXIT_OKAY) {
        free(text);
        return rc;
    }
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_submit(c, text, len, id, name, (int)priority, &rep, err, sizeof err);
    free(text);
    if (st != DUSTCLIENT_OK) {
        if (st == DUSTCLIENT_EINVAL)
            fprintf(stderr, "dustdem submit: %s: %s\n", path, err);
        rc = st == DUSTCLIENT_EINVAL ? EXIT_USAGE : report("submit", st, &rep, err);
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
    if (wait) {
        rc = watch_job(c, job, 1.0, false);
        if (rc == EXIT_OKAY) {
            st = dustclient_result(c, job, &rep, err, sizeof err);
            if (st == DUSTCLIENT_OK)
                print_result_summary(&rep);
            else
                rc = report("submit", st, &rep, err);
            proto_msg_free(&rep);
        }
    }
    dustclient_destroy(&c);
    return rc;
}

static int verb_status(int argc, char **argv)
{
    const char *id = NULL;
    bool json = false;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0)
            json = true;
        else if (argv[i][0] == '-') {
            fprintf(stderr, "dustdem status: unknown option '%s'\n", argv[i]);
            return EXIT_USAGE;
        } else if (id == NULL)
            id = argv[i];
        else {
            fprintf(stderr, "dustdem status: one job id at most\n");
            return EXIT_USAGE;
        }
    }
    dustclient *c;
    int rc = connect_client("status", &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_status_of(c, id, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = report("status", st, &rep, err);
    } else if (json) {
        size_t len;
        char *t = proto_encode(&rep, &len, err, sizeof err);
        if (t != NULL)
            printf("%s\n", t);
        free(t);
    } else if (id != NULL && rep.n_jobs == 1) {
        print_job_detail(&rep.jobs[0]);
    } else {
        print_job_table(&rep);
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

static int verb_watch(int argc, char **argv)
{
    const char *id = NULL;
    double interval = 1.0;
    for (int i = 1; i < argc; i++) {
        bool missing = false;
        const char *v = opt_value(argc, argv, &i, "--interval", &missing);
        if (v != NULL) {
            char *end = NULL;
            interval = strtod(v, &end);
            if (end == v || *end != '\0' || !(interval >= 0.05 && interval <= 3600)) {
                fprintf(stderr, "dustdem watch: --interval must be seconds in [0.05, 3600], got '%s'\n", v);
                return EXIT_USAGE;
            }
        } else if (missing || argv[i][0] == '-') {
            fprintf(stderr, "dustdem watch: %s '%s'\n", missing ? "a value is needed after" : "unknown option",
                    argv[i]);
            return EXIT_USAGE;
        } else if (id == NULL)
            id = argv[i];
        else {
            fprintf(stderr, "dustdem watch: one job id only\n");
            return EXIT_USAGE;
        }
    }
    if (id == NULL) {
        fprintf(stderr, "usage: dustdem watch ID [--interval S]\n");
        return EXIT_USAGE;
    }
    dustclient *c;
    int rc = connect_client("watch", &c);
    if (rc != EXIT_OKAY)
        return rc;
    rc = watch_job(c, id, interval, false);
    dustclient_destroy(&c);
    return rc;
}

static int verb_cancel(int argc, char **argv)
{
    if (argc != 2 || argv[1][0] == '-') {
        fprintf(stderr, "usage: dustdem cancel ID\n");
        return EXIT_USAGE;
    }
    dustclient *c;
    int rc = connect_client("cancel", &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_cancel(c, argv[1], &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK)
        rc = report("cancel", st, &rep, err);
    else
        printf("%s %s\n", rep.job, proto_state_name(rep.state));
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

static int verb_list(int argc, char **argv)
{
    proto_msg req;
    proto_msg_init(&req, PROTO_OP_LIST, false);
    bool json = false;
    for (int i = 1; i < argc; i++) {
        bool missing = false;
        const char *v;
        long lim;
        if (strcmp(argv[i], "--json") == 0) {
            json = true;
        } else if ((v = opt_value(argc, argv, &i, "--state", &missing)) != NULL) {
            char buf[128];
            snprintf(buf, sizeof buf, "%s", v);
            for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
                proto_job_state s;
                if (!proto_state_parse(tok, &s)) {
                    fprintf(stderr, "dustdem list: unknown state '%s' (queued, running, done, failed, cancelled)\n",
                            tok);
                    return EXIT_USAGE;
                }
                req.states |= 1u << s;
            }
        } else if ((v = opt_value(argc, argv, &i, "--name", &missing)) != NULL) {
            snprintf(req.name_prefix, sizeof req.name_prefix, "%s", v);
        } else if ((v = opt_value(argc, argv, &i, "--limit", &missing)) != NULL) {
            if (!parse_int(v, 1, PROTO_MAX_JOBS, &lim)) {
                fprintf(stderr, "dustdem list: --limit must be an integer in [1, %d], got '%s'\n", PROTO_MAX_JOBS, v);
                return EXIT_USAGE;
            }
            req.limit = lim;
        } else {
            fprintf(stderr, "dustdem list: %s '%s'\n", missing ? "a value is needed after" : "unknown argument",
                    argv[i]);
            return EXIT_USAGE;
        }
    }
    dustclient *c;
    int rc = connect_client("list", &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[1024];
    dustclient_status st = dustclient_call(c, &req, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = report("list", st, &rep, err);
    } else if (json) {
        size_t len;
        char *t = proto_encode(&rep, &len, err, sizeof err);
        if (t != NULL)
            printf("%s\n", t);
        free(t);
    } else {
        print_job_table(&rep);
    }
    proto_msg_free(&rep);
    proto_msg_free(&req);
    dustclient_destroy(&c);
    return rc;
}

static int verb_ping(int argc, char **argv)
{
    bool json = argc == 2 && strcmp(argv[1], "--json") == 0;
    if (argc > 2 || (argc == 2 && !json)) {
        fprintf(stderr, "usage: dustdem ping [--json]\n");
        return EXIT_USAGE;
    }
    dustclient *c;
    int rc = connect_client("ping", &c);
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
        rc = report("ping", st, &rep, err);
    } else if (json) {
        size_t len;
        char *t = proto_encode(&rep, &len, err, sizeof err);
        if (t != NULL)
            printf("%s\n", t);
        free(t);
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

static int verb_keygen(int argc, char **argv)
{
    if (argc != 2 || argv[1][0] == '-') {
        fprintf(stderr, "usage: dustdem keygen NAME   (writes NAME.key, secret, and NAME.pub)\n");
        return EXIT_USAGE;
    }
    char pub[64], err[1024];
    dustclient_status st = dustclient_keygen(argv[1], pub, sizeof pub, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        fprintf(stderr, "dustdem keygen: %s\n", err);
        return EXIT_UNREACHABLE;
    }
    printf("%s.key (secret, keep it private) and %s.pub written; public key %s\n", argv[1], argv[1], pub);
    return EXIT_OKAY;
}

/* ---------------------------------------------------------------- main */

typedef struct verb {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} verb;

static const verb verbs[] = {
    {"submit", verb_submit, "SCENE.json [--name N] [--priority P] [--id ID] [--wait]: queue a job, print its id"},
    {"status", verb_status, "[ID] [--json]: one job in detail, or a table of all"},
    {"watch", verb_watch, "ID [--interval S]: a live progress bar until the job ends"},
    {"result", verb_result, "ID [--json]: the result (--json: the job's result.json)"},
    {"cancel", verb_cancel, "ID: cancel a queued or running job"},
    {"list", verb_list, "[--state S,...] [--name PREFIX] [--limit N] [--json]: jobs, newest first"},
    {"ping", verb_ping, "[--json]: is the daemon there, and how loaded"},
    {"keygen", verb_keygen, "NAME: a CURVE key pair, NAME.key and NAME.pub"},
};

#define N_VERBS (sizeof verbs / sizeof verbs[0])

static void usage(FILE *f)
{
    fprintf(f, "usage: dustdem [--endpoint E] [--timeout S] [--retries N] [--server-key F --key F] VERB [ARGS]\n\n"
               "verbs:\n");
    for (size_t i = 0; i < N_VERBS; i++)
        fprintf(f, "  %-7s %s\n", verbs[i].name, verbs[i].summary);
    fprintf(f, "\nenvironment: DUSTDEM_ENDPOINT (default %s), DUSTDEM_TIMEOUT (s per try, default 3),\n"
               "DUSTDEM_RETRIES (default 2), DUSTDEM_SERVER_KEY, DUSTDEM_KEY (CURVE key files)\n"
               "exit status: 0 ok, 1 unreachable or system error, 2 usage or bad scene, 3 refused by the daemon,\n"
               "4 job not finished, 5 job failed or cancelled\n",
            DUSTCLIENT_DEFAULT_ENDPOINT);
}

int main(int argc, char **argv)
{
    g_opts = dustclient_options_default();
    g_opts.endpoint = getenv("DUSTDEM_ENDPOINT");
    g_opts.server_key = getenv("DUSTDEM_SERVER_KEY");
    g_opts.client_key = getenv("DUSTDEM_KEY");
    const char *timeout = getenv("DUSTDEM_TIMEOUT"), *retries = getenv("DUSTDEM_RETRIES");
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        bool missing = false;
        const char *v;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return EXIT_OKAY;
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("dustdem %s (protocol %d)\n", DUST_VERSION, PROTO_VERSION);
            return EXIT_OKAY;
        }
        if ((v = opt_value(argc, argv, &i, "--endpoint", &missing)) != NULL)
            g_opts.endpoint = v;
        else if ((v = opt_value(argc, argv, &i, "--timeout", &missing)) != NULL)
            timeout = v;
        else if ((v = opt_value(argc, argv, &i, "--retries", &missing)) != NULL)
            retries = v;
        else if ((v = opt_value(argc, argv, &i, "--server-key", &missing)) != NULL)
            g_opts.server_key = v;
        else if ((v = opt_value(argc, argv, &i, "--key", &missing)) != NULL)
            g_opts.client_key = v;
        else {
            fprintf(stderr, "dustdem: %s '%s'\n", missing ? "a value is needed after" : "unknown option", argv[i]);
            usage(stderr);
            return EXIT_USAGE;
        }
    }
    if (timeout != NULL && timeout[0] != '\0') {
        char *end = NULL;
        double t = strtod(timeout, &end);
        if (end == timeout || *end != '\0' || !(t >= 0.01 && t <= 3600)) {
            fprintf(stderr, "dustdem: the timeout must be seconds in [0.01, 3600], got '%s'\n", timeout);
            return EXIT_USAGE;
        }
        g_opts.timeout_ms = (int)ceil(t * 1000.0);
    }
    if (retries != NULL && retries[0] != '\0') {
        long r;
        if (!parse_int(retries, 0, 100, &r)) {
            fprintf(stderr, "dustdem: the retries must be an integer in [0, 100], got '%s'\n", retries);
            return EXIT_USAGE;
        }
        g_opts.retries = (int)r;
    }
    if (i >= argc) {
        usage(stderr);
        return EXIT_USAGE;
    }
    for (size_t k = 0; k < N_VERBS; k++)
        if (strcmp(argv[i], verbs[k].name) == 0)
            return verbs[k].run(argc - i, argv + i);
    fprintf(stderr, "dustdem: unknown verb '%s'\n", argv[i]);
    usage(stderr);
    return EXIT_USAGE;
}
