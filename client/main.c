/*
 * main.c -- dustdem: the command line of the job server (library:
 * client.h; protocol: proto/PROTOCOL.md): main, which parses the global
 * options and the verb (options.c) and runs it, and what every verb shares
 * (the client connection, the exit status of a failed call, reading an
 * operand's file, one_request: the runner of the verbs of one request).
 *
 *   dustdem [GLOBAL OPTIONS] VERB [ARGS]
 *     submit SCENE.json [--name N] [--priority P] [--id ID] [--wait]
 *     status [ID] [--json]        watch ID [--interval S]
 *     result ID [--json | --diagnostics]   cancel ID
 *     plot ID --out DIR           (plot.c: the figures of a job)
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
 * The command line is two tables (options.c): `options` (every option of
 * every verb: its name, kind, range and where its value goes in `args`) and
 * `verbs` (name, entry point or request and reply printer, operands, the
 * options it takes, a summary).  One parser walks them, so every verb
 * checks its arguments the same way and its usage line is generated from
 * the same rows; a verb function receives parsed, range-checked arguments.
 * The global options are a third table of the same shape, each with its
 * environment variable.
 *
 * Files: cli.h (the shared types), options.c (the tables and the parser),
 * verbs_jobs.c and verbs_campaigns.c (the verbs), print.c (the tables and
 * summaries they print), main.c.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

dustclient_options g_opts;

#define SCENE_MAX_BYTES (1u << 20)

/* An exit status for a failed call; prints the message. */
int dustdem_report(const char *verb, dustclient_status st, const proto_msg *reply, const char *err)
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

int dustdem_connect(const char *verb, dustclient **c)
{
    char err[1024];
    dustclient_status st = dustclient_new(c, &g_opts, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        fprintf(stderr, "dustdem %s: %s\n", verb, err);
        return st == DUSTCLIENT_EINVAL ? EXIT_USAGE : EXIT_UNREACHABLE;
    }
    return EXIT_OKAY;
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

/* The file named by a verb's operand, and a client; an exit status. */
int dustdem_file_and_client(const args *a, char **text, size_t *len, dustclient **c)
{
    *text = read_file(a->verb, a->operand[0], len);
    if (*text == NULL)
        return EXIT_USAGE;
    int rc = dustdem_connect(a->verb, c);
    if (rc != EXIT_OKAY) {
        free(*text);
        *text = NULL;
    }
    return rc;
}

/* Runs a verb of one request (cli.h: request_fn, show_fn). */
static int one_request(const args *a, request_fn send, show_fn show)
{
    dustclient *c;
    int rc = dustdem_connect(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = send(c, a, &rep, err, sizeof err);
    rc = st != DUSTCLIENT_OK ? dustdem_report(a->verb, st, &rep, err) : show(a, &rep);
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

/* Runs a parsed verb: its own function, or its request and its reply's
 * printing through one_request. */
static int run_verb(const verb_def *v, const args *a)
{
    return v->run != NULL ? v->run(a) : one_request(a, v->send, v->show);
}

int main(int argc, char **argv)
{
    globals g;
    int i = dustdem_parse_globals(argc, argv, &g);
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
        dustdem_usage(stderr);
        return EXIT_USAGE;
    }
    for (size_t k = 0; k < n_verbs; k++) {
        /* "campaign submit": two words, argv from the second on */
        const char *name = verbs[k].name, *sp = strchr(name, ' ');
        int at = i;
        if (sp == NULL ? strcmp(argv[i], name) != 0
                       : (strncmp(argv[i], name, (size_t)(sp - name)) != 0 || argv[i][sp - name] != '\0' ||
                          i + 1 >= argc || strcmp(argv[i + 1], sp + 1) != 0))
            continue;
        at += sp != NULL;
        args a;
        int rc = dustdem_parse_verb(&verbs[k], argc - at, argv + at, &a);
        if (rc < 0)
            return EXIT_OKAY;
        return rc != EXIT_OKAY ? rc : run_verb(&verbs[k], &a);
    }
    if (strcmp(argv[i], "campaign") == 0) {
        if (i + 1 < argc)
            fprintf(stderr, "dustdem campaign: unknown sub-verb '%s'\n", argv[i + 1]);
        for (size_t k = 0; k < n_verbs; k++)
            if (strncmp(verbs[k].name, "campaign ", 9) == 0)
                dustdem_verb_usage(stderr, &verbs[k]);
        return EXIT_USAGE;
    }
    fprintf(stderr, "dustdem: unknown verb '%s'\n", argv[i]);
    dustdem_usage(stderr);
    return EXIT_USAGE;
}
