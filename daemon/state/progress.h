/*
 * progress.h -- progress of a running job: step rate, ETA and the one-line
 * report.
 *
 * The rate is an exponential moving average over wall-clock windows of at
 * least PROGRESS_WINDOW_S seconds of CLOCK_MONOTONIC time, not a cumulative
 * average: the cost of a step grows as contacts form, so the average since
 * the start would mislead the ETA.  The rate is unknown (NaN) until the
 * first window closes.
 *
 * Shared by `dustdemd run` (stderr lines) and, later, the server's status
 * replies; nothing here prints.
 */
#ifndef DAEMON_PROGRESS_H
#define DAEMON_PROGRESS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

#define PROGRESS_WINDOW_S 0.5 /* shortest wall window of one rate sample, s */
#define PROGRESS_EMA_ALPHA 0.3 /* weight of the newest window */

typedef struct progress_rate {
    double t0;       /* wall time at the start of the open window, s */
    int64_t step0;   /* step at the start of the open window */
    double ema;      /* steps per wall second; NaN until the first window */
} progress_rate;

/* Monotonic wall clock, s. */
double progress_now(void);

/* Calendar time (CLOCK_REALTIME), s since the Unix epoch: the times written
 * to status and progress files. */
double progress_unix_now(void);

void progress_rate_init(progress_rate *r, double now, int64_t step);

/* Records that the job is at `step` at wall time `now`; closes the window
 * and updates the average when it is long enough. */
void progress_rate_sample(progress_rate *r, double now, int64_t step);

/* Remaining wall seconds to the job's step limit at the current rate; NaN
 * when the rate or the limit is unknown. */
double progress_eta(const progress_rate *r, const dust_progress *p);

/* The step the run can first end at by a decision: dust_progress
 * decidable_step when the run stops once decided (when_decided), else -1
 * (and -1 when it can never decide before max_time). */
int64_t progress_decidable_step(const dust_progress *p);

/* Remaining wall seconds to progress_decidable_step at the current rate;
 * NaN when the rate is unknown, there is no such step, or it is passed. */
double progress_eta_decidable(const progress_rate *r, const dust_progress *p);

/* "step 12,510  t 1.234e-07 s (41.7%)  1,820 steps/s  decidable from t
 *  2.1e-07 s (ETA 1m02s), at the latest ETA 2m41s  contacts 2,394  N_lar
 *  800" (the ETA part: proto_format_eta); returns buf. */
char *progress_line(char *buf, size_t cap, const dust_progress *p, const progress_rate *r);

/* A duration for people: "0.4s", "12s", "2m41s", "3h05m", "2d04h". */
char *progress_duration(char *buf, size_t cap, double seconds);

#endif /* DAEMON_PROGRESS_H */
