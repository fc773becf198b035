/*
 * options.c -- dustdem's command line: the tables of the verb options, the
 * global options (each with its environment variable) and the verbs, and
 * the parser that walks them with libdustcli's (dustcli.h: range checks;
 * here required options, usage lines and `VERB --help` from the same rows,
 * the global usage).  Used by
 * main (main.c); declared in cli.h.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "dustcli.h"
#include "plot.h"

/* OPT_STATES: a comma-separated list of job states, a bit set (the only
 * kind of libdustcli's tables this parser reads itself) */
enum { OPT_STATES = 1 };

/* A row: name, how it is stored (dustcli.h), its range, the member of
 * `args` (verb options) or `globals` (global options), the value's
 * placeholder in usage lines, the environment variable (global options). */
#define VERB_OPT(n, k, t, lo, hi, m, mt)                                                                       \
    {.name = n, .kind = k, .tag = t, .min = lo, .max = hi, .off = offsetof(args, m),                          \
     .size = sizeof(((args *)0)->m), .meta = mt}
#define GLOBAL_OPT(n, k, lo, hi, m, mt, e)                                                                     \
    {.name = n, .kind = k, .min = lo, .max = hi, .off = offsetof(globals, m), .size = sizeof(((globals *)0)->m), \
     .meta = mt, .env = e}

static const cli_opt verb_options[] = {
    VERB_OPT("--json", CLI_FLAG, 0, 0, 0, json, ""),
    VERB_OPT("--diagnostics", CLI_FLAG, 0, 0, 0, diagnostics, ""),
    VERB_OPT("--wait", CLI_FLAG, 0, 0, 0, wait, ""),
    VERB_OPT("--name", CLI_STRING, 0, 0, 0, name, "N"),
    VERB_OPT("--id", CLI_STRING, 0, 0, 0, id, "ID"),
    VERB_OPT("--priority", CLI_LONG, 0, PROTO_PRIORITY_MIN, PROTO_PRIORITY_MAX, priority, "P"),
    VERB_OPT("--interval", CLI_DOUBLE, 0, 0.05, 3600, interval, "S"),
    VERB_OPT("--state", CLI_CUSTOM, OPT_STATES, 0, 0, states, "S,..."),
    VERB_OPT("--limit", CLI_LONG, 0, 1, PROTO_MAX_JOBS, limit, "N"),
    VERB_OPT("--out", CLI_STRING, 0, 0, 0, out, "DIR"),
    VERB_OPT("--no-figures", CLI_FLAG, 0, 0, 0, no_figures, ""),
};

static const cli_opt global_options[] = {
    GLOBAL_OPT("--endpoint", CLI_STRING, 0, 0, endpoint, "E", "DUSTDEM_ENDPOINT"),
    GLOBAL_OPT("--timeout", CLI_DOUBLE, 0.01, 3600, timeout, "S", "DUSTDEM_TIMEOUT"),
    GLOBAL_OPT("--retries", CLI_LONG, 0, 100, retries, "N", "DUSTDEM_RETRIES"),
    GLOBAL_OPT("--server-key", CLI_STRING, 0, 0, server_key, "F", "DUSTDEM_SERVER_KEY"),
    GLOBAL_OPT("--key", CLI_STRING, 0, 0, key, "F", "DUSTDEM_KEY"),
};

#define N_VERB_OPTIONS (sizeof verb_options / sizeof verb_options[0])
#define N_GLOBAL_OPTIONS (sizeof global_options / sizeof global_options[0])

const verb_def verbs[] = {
    {"submit", verb_submit, NULL, NULL, "SCENE.json", 1, 1, "--name --priority --id --wait",
     "queue a job, print its id"},
    {"status", NULL, send_status, show_status, "[ID]", 0, 1, "--json", "one job in detail, or a table of all"},
    {"watch", verb_watch, NULL, NULL, "ID", 1, 1, "--interval", "a live progress bar until the job ends"},
    {"result", verb_result, NULL, NULL, "ID", 1, 1, "--json --diagnostics",
     "the result (--json: the job's result.json; --diagnostics: its diagnostics.csv)"},
    {"plot", verb_plot, NULL, NULL, "ID", 1, 1, "!--out",
     "energy.png, compression.png, coordination.png of a finished job's diagnostics.csv into DIR"},
    {"cancel", NULL, send_cancel, show_cancel, "ID", 1, 1, "", "cancel a queued or running job"},
    {"list", NULL, send_list, show_list, "", 0, 0, "--state --name --limit --json",
     "jobs, newest first (--name: a name prefix)"},
    {"ping", verb_ping, NULL, NULL, "", 0, 0, "--json", "is the daemon there, and how loaded"},
    {"keygen", verb_keygen, NULL, NULL, "NAME", 1, 1, "", "a CURVE key pair, NAME.key and NAME.pub"},
    {"campaign submit", verb_campaign_submit, NULL, NULL, "FILE.json", 1, 1, "--priority",
     "queue a campaign (one job per run; a threshold search: each run when the search chooses it), print its id; "
     "the same file again changes nothing"},
    {"campaign status", NULL, send_campaign_status, show_campaign_status, "ID", 1, 1, "--json",
     "runs done, running, queued and failed per group, f_gro,mean so far, ETA (a threshold search: per group the "
     "runs used, x_c and its 68 % interval, stopped or not)"},
    {"campaign report", verb_campaign_report, NULL, NULL, "ID", 1, 1, "!--out --no-figures",
     "runs.csv, summary.csv, report.md and the figures into DIR (finished runs so far)"},
    {"campaign list", NULL, send_campaign_list, show_campaign_list, "", 0, 0, "--json", "every campaign, newest first"},
    {"campaign cancel", NULL, send_campaign_cancel, show_campaign_cancel, "ID", 1, 1, "",
     "cancel every queued or running job of a campaign"},
};

const size_t n_verbs = sizeof verbs / sizeof verbs[0];

/* Whether v takes option `name`; *required (may be NULL) whether it must be given. */
static bool verb_option(const verb_def *v, const char *name, bool *required)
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

static bool verb_takes(const verb_def *v, const char *name)
{
    return verb_option(v, name, NULL);
}

/* "[--name N] [--priority P]" for a verb. */
static void option_usage(char *buf, size_t cap, const verb_def *v)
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

void dustdem_verb_usage(FILE *f, const verb_def *v)
{
    char o[256];
    option_usage(o, sizeof o, v);
    fprintf(f, "usage: dustdem %s%s%s%s\n", v->name, v->operands[0] ? " " : "", v->operands, o);
}

/* Stores one option's value; false (message printed) when it is bad.
 * `who` prefixes the message ("dustdem submit", or the variable name). */
static bool set_option(const cli_opt *o, void *base, const char *val, const char *who)
{
    if (o->kind == CLI_CUSTOM && o->tag == OPT_STATES) {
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
        memcpy((char *)base + o->off, &mask, sizeof mask);
        return true;
    }
    if (cli_opt_set(o, base, val) == CLI_OK)
        return true;
    fprintf(stderr, "%s: %s must be %s in [%g, %g], got '%s'\n", who, o->name,
            o->kind == CLI_LONG ? "an integer" : "a number of seconds", o->min, o->max, val);
    return false;
}

/* The option row of table for argv[*i] ("--name V" or "--name=V"); sets
 * *val (advancing *i for a separate value).  NULL when no row matches;
 * *bad when a row matched but its value is missing (message printed). */
static const cli_opt *match_option(const cli_opt *table, size_t n, int argc, char **argv, int *i, const char **val,
                                   bool *bad, const char *who)
{
    const cli_opt *o = NULL;
    int rc = cli_opt_next(table, n, argc, argv, i, &o, val);
    if (rc == CLI_E_VALUE)
        fprintf(stderr, "%s: %s takes no value\n", who, o->name);
    else if (rc == CLI_E_NO_VALUE)
        fprintf(stderr, "%s: %s needs a value\n", who, o->name);
    *bad = rc == CLI_E_VALUE || rc == CLI_E_NO_VALUE;
    return o;
}

/* Parses a verb's arguments (argv[0] is the verb's last word); returns
 * EXIT_OKAY, EXIT_USAGE, or -1 after --help. */
int dustdem_parse_verb(const verb_def *v, int argc, char **argv, args *a)
{
    memset(a, 0, sizeof *a);
    a->verb = v->name;
    a->interval = NAN;
    char who[64];
    snprintf(who, sizeof who, "dustdem %s", v->name);
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        if (strcmp(s, "--help") == 0 || strcmp(s, "-h") == 0) {
            dustdem_verb_usage(stdout, v);
            printf("%s\n", v->summary);
            return -1;
        }
        if (s[0] == '-' && s[1] != '\0') {
            const char *val = NULL;
            bool bad = false;
            const cli_opt *o = match_option(verb_options, N_VERB_OPTIONS, argc, argv, &i, &val, &bad, who);
            if (o == NULL || !verb_takes(v, o->name)) {
                fprintf(stderr, "%s: unknown option '%s'\n", who, s);
                dustdem_verb_usage(stderr, v);
                return EXIT_USAGE;
            }
            if (bad || !set_option(o, a, val, who))
                return EXIT_USAGE;
            continue;
        }
        if (a->n_operands >= v->max_operands) {
            fprintf(stderr, "%s: unexpected argument '%s'\n", who, s);
            dustdem_verb_usage(stderr, v);
            return EXIT_USAGE;
        }
        a->operand[a->n_operands++] = s;
    }
    if (a->n_operands < v->min_operands) {
        dustdem_verb_usage(stderr, v);
        return EXIT_USAGE;
    }
    for (size_t i = 0; i < N_VERB_OPTIONS; i++) {
        bool required = false;
        const char *val = NULL;
        if (verb_options[i].kind != CLI_STRING || !verb_option(v, verb_options[i].name, &required) || !required)
            continue;
        memcpy(&val, (const char *)a + verb_options[i].off, sizeof val);
        if (val == NULL) {
            fprintf(stderr, "%s: %s %s is required\n", who, verb_options[i].name, verb_options[i].meta);
            dustdem_verb_usage(stderr, v);
            return EXIT_USAGE;
        }
    }
    return EXIT_OKAY;
}

void dustdem_usage(FILE *f)
{
    fprintf(f, "usage: dustdem [--endpoint E] [--timeout S] [--retries N] [--server-key F --key F] VERB [ARGS]\n"
               "       dustdem VERB --help\n\nverbs:\n");
    for (size_t i = 0; i < n_verbs; i++) {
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
int dustdem_parse_globals(int argc, char **argv, globals *g)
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
            dustdem_usage(stdout);
            return -1;
        }
        if (strcmp(argv[i], "--version") == 0) {
            printf("dustdem %s (protocol %d)\n", proto_program_version(), PROTO_VERSION);
            return -1;
        }
        const char *val = NULL;
        bool bad = false;
        const cli_opt *o = match_option(global_options, N_GLOBAL_OPTIONS, argc, argv, &i, &val, &bad, "dustdem");
        if (o == NULL) {
            fprintf(stderr, "dustdem: unknown option '%s'\n", argv[i]);
            dustdem_usage(stderr);
            return -2;
        }
        if (bad || !set_option(o, g, val, "dustdem"))
            return -2;
    }
    return i;
}
