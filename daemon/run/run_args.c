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

typedef enum opt_kind {
    OK_FLAG,    /* bool, no value */
    OK_DIR,     /* const char *, non-empty */
    OK_INT,     /* int64_t in [min, max] */
    OK_THREADS, /* int in [1, MAX_THREADS] */
    OK_SECONDS, /* double in [min, max], finite */
    OK_POLICY,  /* int: a final_policy name (final.h) */
    OK_ENGINE   /* int, a dust_engine by name */
} opt_kind;

typedef struct opt {
    const char *name;
    opt_kind kind;
    size_t off; /* member of run_args */
    double min, max;
} opt;

#define A(m) offsetof(run_args, m)
static const opt options[] = {
    {"--out", OK_DIR, A(out_dir), 0, 0},
    {"--resume", OK_DIR, A(resume_dir), 0, 0},
    {"--resume-or-start", OK_FLAG, A(resume_or_start), 0, 0},
    {"--threads", OK_THREADS, A(threads), 1, MAX_THREADS},
    {"--checkpoint-every-steps", OK_INT, A(every_steps), 0, MAX_COUNT},
    {"--checkpoint-every-seconds", OK_SECONDS, A(every_seconds), 0, 1e9},
    {"--keep", OK_INT, A(keep), 1, 1000},
    {"--stop-on-checkpoint-error", OK_FLAG, A(stop_on_error), 0, 0},
    {"--snapshot-every-steps", OK_INT, A(snapshot_every), 0, MAX_COUNT},
    {"--max-wall-seconds", OK_SECONDS, A(max_wall), 0, 1e9},
    {"--stop-at-step", OK_INT, A(stop_at), 0, MAX_COUNT},
    {"--keep-finished", OK_POLICY, A(keep_finished), 0, 0},
    {"--wait-lock", OK_SECONDS, A(wait_lock), 0, 1e7},
    {"--progress-every", OK_SECONDS, A(progress_every), 0, 1e7},
    {"--engine", OK_ENGINE, A(engine), 0, 0},
    {"--max-particles", OK_INT, A(max_particles), 1, MAX_COUNT},
    {"--state", OK_DIR, A(state_dir), 0, 0},
    {"--quiet", OK_FLAG, A(quiet), 0, 0},
    {"-q", OK_FLAG, A(quiet), 0, 0},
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

static int set_value(run_args *a, const opt *o, const char *val)
{
    char *at = (char *)a + o->off;
    if (o->kind == OK_DIR) {
        if (val[0] == '\0')
            return usage_error("%s needs a directory", o->name);
        memcpy(at, &val, sizeof val);
        return DUSTDEMD_EXIT_OK;
    }
    if (o->kind == OK_POLICY) {
        final_policy p;
        if (!final_policy_parse(val, &p))
            return usage_error("%s must be snapshot, checkpoint or all, got '%s'", o->name, val);
        int v = (int)p;
        memcpy(at, &v, sizeof v);
        return DUSTDEMD_EXIT_OK;
    }
    if (o->kind == OK_ENGINE) {
        int e = dust_engine_parse(val);
        if (e < 0)
            return usage_error("%s must be cpu, cuda or gpu-host, got '%s'", o->name, val);
        memcpy(at, &e, sizeof e);
        return DUSTDEMD_EXIT_OK;
    }
    char *end = NULL;
    errno = 0;
    double d = strtod(val, &end);
    if (errno != 0 || end == val || *end != '\0' || !isfinite(d) || d < o->min || d > o->max ||
        (o->kind != OK_SECONDS && d != floor(d))) {
        char range[96];
        snprintf(range, sizeof range, "%s in [%.17g, %.17g], got", o->kind == OK_SECONDS ? "a number" : "an integer",
                 o->min, o->max);
        fprintf(stderr, "dustdemd run: %s must be %s '%s' (see dustdemd run --help)\n", o->name, range, val);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (o->kind == OK_INT) {
        int64_t v = (int64_t)d;
        memcpy(at, &v, sizeof v);
    } else if (o->kind == OK_THREADS) {
        int v = (int)d;
        memcpy(at, &v, sizeof v);
    } else {
        memcpy(at, &d, sizeof d);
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
        const char *eq = strchr(arg, '=');
        size_t nlen = eq ? (size_t)(eq - arg) : strlen(arg);
        const opt *o = NULL;
        for (size_t k = 0; k < N_OPTIONS; k++)
            if (strlen(options[k].name) == nlen && strncmp(arg, options[k].name, nlen) == 0)
                o = &options[k];
        if (o == NULL)
            return usage_error("unknown option '%s'", arg);
        if (o->kind == OK_FLAG) {
            if (eq)
                return usage_error("%s takes no value", o->name);
            bool t = true;
            memcpy((char *)a + o->off, &t, sizeof t);
            continue;
        }
        const char *val = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
        if (val == NULL)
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
