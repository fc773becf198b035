/*
 * run_args.c -- parsing the command line of `dustdemd run` (run_args.h).
 *
 * Layout: the usage text; the option table; the parser; the checks of
 * combinations (a scene or --resume, --out with a scene only).
 */
#define _POSIX_C_SOURCE 200809L

#include "run_args.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dustcli.h"
#include "final.h"
#include "run.h"
#include "scene.h"

#define MAX_THREADS 1024
#define MAX_COUNT 9007199254740991.0 /* 2^53 - 1 */

static const char usage_text[] =
    "usage: dustdemd run SCENE.json --out DIR [options]\n"
    "       dustdemd run --resume DIR [options]\n"
    "       dustdemd run SCENE.json --out DIR --resume-or-start [options]\n"
    "\n"
    "Runs one scene in the foreground and writes DIR/result.json (atomically).\n"
    "Checkpoints go to DIR/checkpoint-<step>.h5 (HDF5, docs/checkpoint.md): one\n"
    "at the start, periodic ones, one at the end, and one on SIGTERM, SIGINT or\n"
    "SIGUSR1, after which the run stops with exit status 4.  --resume DIR\n"
    "continues the newest checkpoint of DIR that passes every check and ends\n"
    "with the same result.json as a run that never stopped.  Progress goes to\n"
    "stderr and DIR/progress.json, a summary to stdout.  One process per DIR:\n"
    "a second one is refused (exit 5) or, with --wait-lock, waits.\n"
    "\n"
    "options:\n"
    "  --out DIR                      output directory, created if needed\n"
    "  --resume DIR                   continue the run in DIR (no SCENE)\n"
    "  --resume-or-start              with SCENE and --out: resume when DIR holds\n"
    "                                 checkpoints (of the same scene), else start\n"
    "  --threads N                    OpenMP threads, 1..1024; results are bitwise\n"
    "                                 identical for any N (default: 1 below 10,000\n"
    "                                 particles, else the online CPUs)\n"
    "  --checkpoint-every-steps N     a checkpoint every N steps (0: off; default\n"
    "                                 off, or the scene's checkpoint.every_steps)\n"
    "  --checkpoint-every-seconds T   a checkpoint every T s of wall time (0: off;\n"
    "                                 default 900)\n"
    "  --keep K                       checkpoints kept, >= 1 (default 2)\n"
    "  --stop-on-checkpoint-error     stop (exit 1) when a checkpoint cannot be\n"
    "                                 written, instead of reporting it and going on\n"
    "  --snapshot-every-steps N       a snapshot (DIR/snapshots/, DIR/snapshots.xmf\n"
    "                                 for ParaView) every N steps (0: off, default)\n"
    "  --max-wall-seconds S           checkpoint and stop (exit 4) before S seconds\n"
    "                                 of wall time have passed in this process\n"
    "  --stop-at-step N               checkpoint and stop (exit 4) at step N\n"
    "  --keep-finished P              once finished, keep: snapshot (the final\n"
    "                                 state as a snapshot for ParaView; every\n"
    "                                 checkpoint removed), checkpoint (the final\n"
    "                                 one only) or all (default: the final\n"
    "                                 checkpoint and those --keep left)\n"
    "  --wait-lock S                  when another process holds DIR's lock (a\n"
    "                                 copy of this run still writing it), wait up\n"
    "                                 to S seconds for it (default: refuse at once,\n"
    "                                 exit 5)\n"
    "  --progress-every S             rewrite DIR/progress.json (state, step, rate,\n"
    "                                 ETA, newest checkpoint, exit status and\n"
    "                                 message at the end) every S seconds of wall\n"
    "                                 time (default 10; 0: only at the start,\n"
    "                                 after checkpoints and at the end)\n"
    "  --engine cpu|cuda|gpu-host     the engine that runs the steps (default: the\n"
    "                                 scene's \"engine\", else cpu); a checkpoint of one\n"
    "                                 engine resumes on another (docs/gpu.md)\n"
    "  --max-particles N              refuse the scene (exit 2, nothing simulated)\n"
    "                                 when it has more than N particles once its\n"
    "                                 aggregates are built (default: no limit)\n"
    "  --state STATE                  server mode, as the job server's Slurm jobs\n"
    "                                 run: \"job\": ID aggregates are read from\n"
    "                                 STATE/jobs/ID (STATE: the server's --state)\n"
    "                                 and \"path\" aggregates are refused\n"
    "  --quiet                        no progress or checkpoint lines\n"
    "  --help                         this text and the scene keys\n"
    "\n"
    "exit status: 0 done, 1 system error (also: a checkpoint failed with\n"
    "--stop-on-checkpoint-error), 2 usage error, scene refused or no valid\n"
    "checkpoint (nothing written), 3 simulation error (no result.json),\n"
    "4 checkpointed and stopped (signal, --max-wall-seconds, --stop-at-step):\n"
    "continue with --resume DIR, 5 DIR is locked by another process (nothing\n"
    "done; try again later)\n";

const char *run_usage(void)
{
    return usage_text;
}

static void print_help(void)
{
    fputs(usage_text, stdout);
    size_t need = proto_scene_describe(NULL, 0);
    char *buf = malloc(need + 1);
    if (buf == NULL)
        return;
    proto_scene_describe(buf, need + 1);
    fputs("\nscene keys (SI units; time_step in units of t_c):\n", stdout);
    fputs(buf, stdout);
    free(buf);
}

/* ------------------------------------------------------------ the table */

/* the kinds this parser reads itself (libdustcli's CLI_CUSTOM), and the
 * tags of the others' messages */
enum {
    OK_NUMBER = 0, /* "an integer" (or "a number" for a CLI_DOUBLE) */
    OK_DIR,        /* CLI_STRING, non-empty */
    OK_POLICY,     /* CLI_CUSTOM, int: a final_policy name (final.h) */
    OK_ENGINE      /* CLI_CUSTOM, int: a dust_engine by name */
};

#define OPT(n, k, t, m, lo, hi)                                                                                        \
    {                                                                                                                  \
        .name = n, .kind = k, .tag = t, .min = lo, .max = hi, .off = offsetof(run_args, m),                            \
        .size = sizeof(((run_args *)0)->m)                                                                             \
    }
static const cli_opt options[] = {
    OPT("--out", CLI_STRING, OK_DIR, out_dir, 0, 0),
    OPT("--resume", CLI_STRING, OK_DIR, resume_dir, 0, 0),
    OPT("--resume-or-start", CLI_FLAG, 0, resume_or_start, 0, 0),
    OPT("--threads", CLI_INT, 0, threads, 1, MAX_THREADS),
    OPT("--checkpoint-every-steps", CLI_INT64, 0, every_steps, 0, MAX_COUNT),
    OPT("--checkpoint-every-seconds", CLI_DOUBLE, 0, every_seconds, 0, 1e9),
    OPT("--keep", CLI_INT64, 0, keep, 1, 1000),
    OPT("--stop-on-checkpoint-error", CLI_FLAG, 0, stop_on_error, 0, 0),
    OPT("--snapshot-every-steps", CLI_INT64, 0, snapshot_every, 0, MAX_COUNT),
    OPT("--max-wall-seconds", CLI_DOUBLE, 0, max_wall, 0, 1e9),
    OPT("--stop-at-step", CLI_INT64, 0, stop_at, 0, MAX_COUNT),
    OPT("--keep-finished", CLI_CUSTOM, OK_POLICY, keep_finished, 0, 0),
    OPT("--wait-lock", CLI_DOUBLE, 0, wait_lock, 0, 1e7),
    OPT("--progress-every", CLI_DOUBLE, 0, progress_every, 0, 1e7),
    OPT("--engine", CLI_CUSTOM, OK_ENGINE, engine, 0, 0),
    OPT("--max-particles", CLI_INT64, 0, max_particles, 1, MAX_COUNT),
    OPT("--state", CLI_STRING, OK_DIR, state_dir, 0, 0),
    OPT("--quiet", CLI_FLAG, 0, quiet, 0, 0),
    OPT("-q", CLI_FLAG, 0, quiet, 0, 0),
};
#define N_OPTIONS (sizeof options / sizeof options[0])

/* --------------------------------------------------------------- parser */

#if defined(__GNUC__)
#define ARGS_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define ARGS_PRINTF(a, b)
#endif

static int usage_error(const char *fmt, ...) ARGS_PRINTF(1, 2);
static int usage_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("dustdemd run: ", stderr);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputs(" (see dustdemd run --help)\n", stderr);
    return DUSTDEMD_EXIT_USAGE;
}

static int set_value(run_args *a, const cli_opt *o, const char *val)
{
    char *at = (char *)a + o->off;
    if (o->tag == OK_DIR && val[0] == '\0')
        return usage_error("%s needs a directory", o->name);
    if (o->tag == OK_POLICY) {
        final_policy p;
        if (!final_policy_parse(val, &p))
            return usage_error("%s must be snapshot, checkpoint or all, got '%s'", o->name, val);
        int v = (int)p;
        memcpy(at, &v, sizeof v);
        return DUSTDEMD_EXIT_OK;
    }
    if (o->tag == OK_ENGINE) {
        int e = dust_engine_parse(val);
        if (e < 0)
            return usage_error("%s must be cpu, cuda or gpu-host, got '%s'", o->name, val);
        memcpy(at, &e, sizeof e);
        return DUSTDEMD_EXIT_OK;
    }
    if (cli_opt_set(o, a, val) != CLI_OK) {
        char range[96];
        snprintf(range, sizeof range, "%s in [%.17g, %.17g], got", o->kind == CLI_DOUBLE ? "a number" : "an integer",
                 o->min, o->max);
        fprintf(stderr, "dustdemd run: %s must be %s '%s' (see dustdemd run --help)\n", o->name, range, val);
        return DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}

int run_args_parse(int argc, char **argv, run_args *a)
{
    memset(a, 0, sizeof *a);
    a->every_steps = a->keep = a->snapshot_every = a->stop_at = a->max_particles = -1;
    a->every_seconds = a->max_wall = a->wait_lock = a->progress_every = NAN;
    a->keep_finished = -1;
    a->engine = -1;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            print_help();
            return -1;
        }
        if (arg[0] != '-' || arg[1] == '\0') {
            if (a->scene_path != NULL)
                return usage_error("one scene file only (got '%s' and '%s')", a->scene_path, arg);
            a->scene_path = arg;
            continue;
        }
        const cli_opt *o = NULL;
        const char *val = NULL;
        int next = cli_opt_next(options, N_OPTIONS, argc, argv, &i, &o, &val);
        if (next == CLI_E_UNKNOWN)
            return usage_error("unknown option '%s'", arg);
        if (next == CLI_E_VALUE)
            return usage_error("%s takes no value", o->name);
        if (next == CLI_E_NO_VALUE)
            return usage_error("%s needs a value", o->name);
        int rc = set_value(a, o, val);
        if (rc != DUSTDEMD_EXIT_OK)
            return rc;
    }

    /* combinations */
    if (a->resume_dir != NULL) {
        if (a->scene_path != NULL)
            return usage_error("--resume takes the scene from the checkpoint; give no scene file (got '%s')",
                               a->scene_path);
        if (a->out_dir != NULL)
            return usage_error("--resume DIR writes into DIR; --out '%s' does not apply", a->out_dir);
        if (a->resume_or_start)
            return usage_error("--resume and --resume-or-start exclude each other");
        return DUSTDEMD_EXIT_OK;
    }
    if (a->scene_path == NULL || a->out_dir == NULL) {
        fprintf(stderr, "dustdemd run: %s\n%s",
                a->scene_path == NULL ? "a scene file (or --resume DIR) is required" : "--out DIR is required",
                usage_text);
        return DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}
