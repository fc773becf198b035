/*
 * exit_status.h -- the exit statuses of dustdemd, shared by every verb
 * (main.c, run/, serve/).  Scripts and the Slurm executor rely on them
 * (deploy/slurm/dustdem-job.sh: 0 done, 4 and 5 continue in a new Slurm
 * window, anything else ends the job).
 *
 *   0  finished (run: DIR/result.json written; serve: a clean stop)
 *   1  system error (out of memory, a file or socket that cannot be
 *      written or bound; serve: its state directory locked by another
 *      server)
 *   2  usage error or bad input (a refused scene, no valid checkpoint to
 *      resume); nothing was written
 *   3  the simulation failed (e.g. a non-finite value); no result.json
 *   4  checkpointed and stopped (SIGTERM, SIGINT, SIGUSR1,
 *      --max-wall-seconds, --stop-at-step): continue with
 *      `dustdemd run --resume DIR`
 *   5  run: DIR is locked by another process (another copy of the run
 *      still writes it, e.g. on a node Slurm believes dead); nothing was
 *      done: try again later (--wait-lock waits for it first)
 */
#ifndef DAEMON_EXIT_STATUS_H
#define DAEMON_EXIT_STATUS_H

enum {
    DUSTDEMD_EXIT_OK = 0,
    DUSTDEMD_EXIT_SYSTEM = 1,
    DUSTDEMD_EXIT_USAGE = 2,
    DUSTDEMD_EXIT_SIMULATION = 3,
    DUSTDEMD_EXIT_STOPPED = 4,
    DUSTDEMD_EXIT_BUSY = 5
};

#endif /* DAEMON_EXIT_STATUS_H */
