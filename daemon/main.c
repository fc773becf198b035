/*
 * main.c -- dustdemd: the command-line entry point, a table of verbs.
 *
 *   dustdemd run SCENE.json --out DIR [options]   (run_args.h)
 *   dustdemd run --resume DIR [options]
 *   dustdemd inspect FILE [--dump]                 (inspect.h)
 *   dustdemd materials                             (materials.h)
 *   dustdemd serve [--state DIR] [--bind ENDPOINT]  (serve.h)
 *   dustdemd campaign expand FILE --out DIR         (campaign_cmd.h)
 *   dustdemd campaign report DIR --out REPORT
 *   dustdemd campaign next FILE --runs DIR [--out OUT]  (search_next.h)
 *   dustdemd plot DIR --out OUT                   (watch_cmd.h)
 *   dustdemd render DIR --out OUT [--at T1,...]
 *   dustdemd --version | --help
 *   dustdemd VERB --help
 *
 * Each verb is a row of `verbs` (name, entry point, one-line summary); main
 * only finds the row and hands over argv from the verb on, so adding a verb
 * is adding a row and its file.  Exit statuses are shared by all verbs
 * (exit_status.h): 0 ok, 1 system error, 2 usage error or bad input, 3 simulation
 * error, 4 checkpointed and stopped (continue with run --resume).  Only this file and the verbs' *_main functions decide exit codes;
 * the libraries return statuses.
 */
#include <stdio.h>
#include <string.h>

#include "campaign_cmd.h"
#include "dust.h"
#include "exit_status.h"
#include "inspect.h"
#include "materials.h"
#include "run.h"
#include "serve.h"
#include "watch_cmd.h"

typedef struct verb {
    const char *name;
    int (*main)(int argc, char **argv); /* argv[0] is the verb */
    const char *summary;
} verb;

static const verb verbs[] = {
    {"run", run_main, "run one scene in the foreground (checkpoints, resume), write DIR/result.json"},
    {"inspect", inspect_main, "check a checkpoint file and summarise it (--dump: the whole state)"},
    {"materials", materials_main, "the material presets, their sources and derived pair constants (Markdown)"},
    {"serve", serve_main, "the job server: clients submit, watch and fetch jobs over ZeroMQ (serve.h)"},
    {"plot", plot_main, "figures of a run's diagnostics.csv: energy.png, compression.png, coordination.png"},
    {"render", render_main, "cross-sections of a run's states through the collision axis (PNG per time, grid)"},
    {"campaign", campaign_main, "campaigns without a daemon: expand FILE --out DIR (a scene per run), report DIR, next FILE --runs DIR (a threshold search, a round)"},
};

#define N_VERBS (sizeof verbs / sizeof verbs[0])

static void print_usage(FILE *f)
{
    fprintf(f, "usage: dustdemd VERB [ARGS]   (dustdemd VERB --help for details)\n"
               "       dustdemd --version | --help\n\nverbs:\n");
    for (size_t i = 0; i < N_VERBS; i++)
        fprintf(f, "  %-10s %s\n", verbs[i].name, verbs[i].summary);
    fprintf(f, "\nexit status: 0 ok, 1 system error, 2 usage error or bad input, 3 simulation error,\n"
               "4 checkpointed and stopped (continue with: dustdemd run --resume DIR)\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_usage(stderr);
        return DUSTDEMD_EXIT_USAGE;
    }
    const char *a = argv[1];
    if (strcmp(a, "--version") == 0 || strcmp(a, "-V") == 0) {
        printf("dustdemd %s\n", DUST_VERSION);
        return DUSTDEMD_EXIT_OK;
    }
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0 || strcmp(a, "help") == 0) {
        print_usage(stdout);
        return DUSTDEMD_EXIT_OK;
    }
    for (size_t i = 0; i < N_VERBS; i++)
        if (strcmp(a, verbs[i].name) == 0)
            return verbs[i].main(argc - 1, argv + 1);
    fprintf(stderr, "dustdemd: unknown verb '%s'\n", a);
    print_usage(stderr);
    return DUSTDEMD_EXIT_USAGE;
}
