/*
 * run_args.h -- the command line of `dustdemd run` (usage text: run_args.c).
 *
 *   dustdemd run SCENE.json --out DIR [options]    a new run
 *   dustdemd run --resume DIR [options]             continue the newest valid
 *                                                   checkpoint of DIR
 *   dustdemd run SCENE.json --out DIR --resume-or-start
 *                                                   resume when DIR holds
 *                                                   checkpoints of this scene,
 *                                                   else start (batch jobs)
 *
 * --state STATE is the job server's mode (its Slurm jobs): scene files are
 * the server's clients', so "job" aggregates are resolved in STATE/jobs
 * and "path" ones refused (daemon/state/particles.h).
 *
 * Options are one declarative table (name, kind, bounds, where the value
 * goes); `--opt value` and `--opt=value` are both accepted.  Values that
 * are not given stay "unset" (-1 or NaN) so that the scene's run options or
 * a checkpoint's stored ones apply; run.c merges them.
 */
#ifndef DAEMON_RUN_ARGS_H
#define DAEMON_RUN_ARGS_H

#include <stdbool.h>
#include <stdint.h>

typedef struct run_args {
    const char *scene_path;  /* SCENE.json, or NULL with --resume */
    const char *out_dir;     /* --out */
    const char *resume_dir;  /* --resume */
    bool resume_or_start;    /* --resume-or-start */
    bool quiet;              /* --quiet */
    bool stop_on_error;      /* --stop-on-checkpoint-error */
    int threads;             /* --threads; 0: the default */
    int64_t every_steps;     /* --checkpoint-every-steps; -1: unset, 0: off */
    double every_seconds;    /* --checkpoint-every-seconds; NaN: unset, 0: off */
    int64_t keep;            /* --keep; -1: unset */
    int64_t snapshot_every;  /* --snapshot-every-steps; -1: unset, 0: off */
    double max_wall;         /* --max-wall-seconds; NaN: unset */
    int64_t stop_at;         /* --stop-at-step; -1: unset */
    int keep_finished;       /* --keep-finished (final.h final_policy); -1: unset (keep as rotated) */
    double wait_lock;        /* --wait-lock; NaN: unset (do not wait) */
    double progress_every;   /* --progress-every; NaN: unset (10 s), 0: off */
    int engine;              /* --engine (a dust_engine); -1: the scene's */
    int64_t max_particles;   /* --max-particles; -1: no limit */
    const char *state_dir;   /* --state: the job server's state folder ("job" read there, "path" refused) */
} run_args;

/* Parses argv (argv[0] is "run").  Returns -1 when --help was printed,
 * otherwise an exit status (DUSTDEMD_EXIT_OK to go on); usage errors are
 * reported on stderr. */
int run_args_parse(int argc, char **argv, run_args *a);

/* The usage text of `run`. */
const char *run_usage(void);

#endif /* DAEMON_RUN_ARGS_H */
