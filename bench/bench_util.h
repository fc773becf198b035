/*
 * bench_util.h -- what the table benchmarks (accuracy/, stopping.c) share:
 * the process CPU clock, CSV splitting and the command line of their
 * list / task / table verbs.  Header-only, every function static inline.
 */
#ifndef DUST_BENCH_UTIL_H
#define DUST_BENCH_UTIL_H
#include <string.h>
#include <time.h>

/* CPU seconds of the process (CLOCK_PROCESS_CPUTIME_ID): the machines are
 * shared, so wall time would measure the neighbours. */
static inline double bench_cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Splits a CSV line in place at commas (and the newline); at most cap
 * fields. */
static inline int bench_split(char *line, char **f, int cap)
{
    int n = 0;
    for (char *save = NULL, *tok = strtok_r(line, ",\n", &save); tok && n < cap; tok = strtok_r(NULL, ",\n", &save))
        f[n++] = tok;
    return n;
}

/* The options of `VERB [--quick] [--no-regime] [--raw DIR] [--out DIR]
 * [--command TEXT] [--machine TEXT] [--revision TEXT] WORDS...`. */
#define BENCH_MAX_WORDS 16
typedef struct bench_args {
    const char *verb, *raw, *outdir, *command, *machine, *revision;
    int quick, no_regime, nw;
    char *words[BENCH_MAX_WORDS];
} bench_args;

static inline bench_args bench_parse(int argc, char **argv, const char *default_command)
{
    bench_args a;
    memset(&a, 0, sizeof a);
    a.verb = argc > 1 ? argv[1] : "";
    a.command = default_command;
    a.machine = a.revision = "";
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--quick"))
            a.quick = 1;
        else if (!strcmp(argv[i], "--no-regime"))
            a.no_regime = 1;
        else if (!strcmp(argv[i], "--raw") && i + 1 < argc)
            a.raw = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc)
            a.outdir = argv[++i];
        else if (!strcmp(argv[i], "--command") && i + 1 < argc)
            a.command = argv[++i];
        else if (!strcmp(argv[i], "--machine") && i + 1 < argc)
            a.machine = argv[++i];
        else if (!strcmp(argv[i], "--revision") && i + 1 < argc)
            a.revision = argv[++i];
        else if (a.nw < BENCH_MAX_WORDS)
            a.words[a.nw++] = argv[i];
    }
    return a;
}
#endif
