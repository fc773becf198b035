/*
 * hold.h -- test-only hold points of a run: the run stops at a named point
 * and waits until the test releases it, so that a test kills, freezes,
 * cancels or inspects a run at a known step instead of guessing how fast
 * the machine is.
 *
 * Read once from the environment variable DUSTDEM_HOLD; when it is unset
 * (every production run) no point ever holds.  Syntax:
 *
 *   DUSTDEM_HOLD=SPEC[,SPEC...]
 *     SPEC   [NAME/]POINT
 *     NAME   the run folder's last path component (a job id under a server,
 *            a run id in a campaign); without NAME the point holds every run
 *     POINT  step:N  the run has advanced to step N (its chunks end on N;
 *                    the checkpoint and snapshot due at N are written first);
 *                    a run that starts at or after step N does not hold there
 *            start   the run is set up (and has checkpointed step 0), no step
 *                    taken yet; every start of the run holds, a resumed one
 *                    included
 *            end     result.json is written; the run has not yet said done
 *
 * Holding, the run writes progress.json (state running, its step) and then
 * the file DIR/hold.<point> (hold.step-N, hold.start, hold.end) holding the
 * step, and waits until that file is removed: that releases it.  A stop
 * signal (SIGTERM, SIGINT, SIGUSR1) ends the hold too, and the run then
 * stops as it would have at that step (a checkpoint, exit 4); at `end` it
 * exits as done.  The hold file is removed when the hold ends.
 *
 * Under `dustdemd serve --executor local` the worker threads hold at the
 * same points (daemon/serve/workers.c) and the server's cancel and stop end
 * a hold as the signals do (a cancel held at `end`: the job is done; a
 * stop: checkpoint, the job queued again).  With --executor slurm each
 * Slurm job's `dustdemd run` inherits the variable.
 *
 * An invalid value is reported by hold_check (the runner and the server
 * refuse to start) rather than ignored, so a mistyped test cannot pass by
 * holding nothing.
 */
#ifndef DAEMON_HOLD_H
#define DAEMON_HOLD_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

typedef enum hold_kind { HOLD_STEP = 0, HOLD_START, HOLD_END } hold_kind;

/* Parses DUSTDEM_HOLD; 0 when unset or valid, else -1 with a message. */
int hold_check(char *err, size_t errlen);

/* The first step after `step` at which the run in `dir` holds, or -1. */
int64_t hold_next_step(const char *dir, int64_t step);

/* Whether the run in `dir` holds at point `kind` (for HOLD_STEP: at `step`). */
int hold_wanted(const char *dir, hold_kind kind, int64_t step);

/* Holds: writes DIR/hold.<point> and waits until it is removed or *stop
 * becomes non-zero.  Returns 0 when released, 1 when stopped by *stop,
 * -1 when the hold file cannot be written (err says why; no wait). */
int hold_wait(const char *dir, hold_kind kind, int64_t step, volatile sig_atomic_t *stop, char *err,
              size_t errlen);

/* hold_wait for a caller whose stop is not a signal flag (a worker thread
 * of the server: its cancel and stop commands): stopped(arg) is asked at
 * every poll, and a non-zero answer ends the hold (returns 1). */
int hold_wait_fn(const char *dir, hold_kind kind, int64_t step, int (*stopped)(void *), void *arg, char *err,
                 size_t errlen);

#endif /* DAEMON_HOLD_H */
