/*
 * cli.h -- private to the dustdem command (client/: main.c, options.c,
 * verbs_jobs.c, verbs_campaigns.c, print.c): its exit statuses, the parsed
 * arguments of a verb, the table of verbs, and the functions those files
 * call in one another (dustdem_*, and the verbs verb_*, send_*, show_*,
 * print_*).  The library the verbs call is client.h.
 */
#ifndef DUSTDEM_CLI_H
#define DUSTDEM_CLI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "client.h"
#include "messages.h"

enum { EXIT_OKAY = 0, EXIT_UNREACHABLE = 1, EXIT_USAGE = 2, EXIT_REFUSED = 3, EXIT_UNFINISHED = 4, EXIT_ENDED = 5 };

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

/* The client options of every request (from the global options, main.c). */
extern dustclient_options g_opts;

/* The global options, parsed into these (then copied into g_opts). */
typedef struct globals {
    const char *endpoint, *server_key, *key;
    double timeout;  /* NaN: the library's default */
    long retries;    /* -1: the library's default */
} globals;

/* A verb of one request: connect, send it, print the reply (show, which
 * also handles --json) or report the failure, clean up (one_request). */
typedef dustclient_status (*request_fn)(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
typedef int (*show_fn)(const args *a, const proto_msg *rep);

/* A verb: a row of the table `verbs` (options.c).  A verb of one request
 * has no `run` but `send` (the request) and `show` (the reply), and
 * one_request runs it; the others have a function of their own. */
typedef struct verb_def {
    const char *name;
    int (*run)(const args *a); /* NULL: one_request(a, send, show) */
    request_fn send;
    show_fn show;
    const char *operands;  /* usage text of the operands, e.g. "SCENE.json" or "[ID]" */
    int min_operands, max_operands;
    const char *options;   /* the options it takes, space-separated; "!--out": a required one */
    const char *summary;
} verb_def;

/* The verbs, in the order of the usage text (options.c). */
extern const verb_def verbs[];
extern const size_t n_verbs;

/* main.c: what every verb shares */
int dustdem_report(const char *verb, dustclient_status st, const proto_msg *reply, const char *err);
int dustdem_connect(const char *verb, dustclient **c);
int dustdem_file_and_client(const args *a, char **text, size_t *len, dustclient **c);

/* options.c: the parser */
void dustdem_verb_usage(FILE *f, const verb_def *v);
int dustdem_parse_verb(const verb_def *v, int argc, char **argv, args *a);
void dustdem_usage(FILE *f);
int dustdem_parse_globals(int argc, char **argv, globals *g);

/* print.c: printing */
char *dustdem_when(char *buf, size_t cap, double unix_s);
void dustdem_progress_text(char *buf, size_t cap, const proto_job_status *j);
void print_job_table(const proto_msg *m);
void print_job_detail(const proto_job_status *j);
void dustdem_print_json(const proto_msg *m);
void print_result_summary(const proto_msg *m);
void print_campaign_status(const proto_msg *m);

/* verbs_jobs.c: the job verbs */
int verb_result(const args *a);
int verb_submit(const args *a);
dustclient_status send_status(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
int show_status(const args *a, const proto_msg *rep);
int verb_watch(const args *a);
dustclient_status send_cancel(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
int show_cancel(const args *a, const proto_msg *rep);
dustclient_status send_list(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
int show_list(const args *a, const proto_msg *rep);
int verb_ping(const args *a);
int verb_keygen(const args *a);

/* verbs_campaigns.c: the campaign verbs */
int verb_campaign_submit(const args *a);
dustclient_status send_campaign_status(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
int show_campaign_status(const args *a, const proto_msg *rep);
int verb_campaign_report(const args *a);
dustclient_status send_campaign_list(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
int show_campaign_list(const args *a, const proto_msg *rep);
dustclient_status send_campaign_cancel(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen);
int show_campaign_cancel(const args *a, const proto_msg *rep);

#endif /* DUSTDEM_CLI_H */
