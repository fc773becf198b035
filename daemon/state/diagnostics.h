/*
 * diagnostics.h -- DIR/diagnostics.csv, a run's time series
 * (docs/diagnostics.md; the samples come from dust_job_diagnostics).
 *
 * A header line, then one row per sample, in step order: every
 * diagnostics.every_steps steps (step 0 included) and the run's last step.
 * Doubles are printed with %.17g, so a row reads back bit for bit (the last
 * row's energies are result.json's energy_final).
 *
 * Resume: diag_open with the checkpoint's step keeps the rows up to and
 * including it, drops those after (a run killed after its last checkpoint
 * wrote them) and any torn last line, rewriting the file atomically; the
 * rows that follow are the ones an uninterrupted run writes, so the file
 * is byte for byte the same.
 */
#ifndef DUSTDEMD_DIAGNOSTICS_H
#define DUSTDEMD_DIAGNOSTICS_H

#include <stddef.h>
#include <stdint.h>

#include "dust.h"
#include "scene.h"

#define DIAG_FILE_NAME "diagnostics.csv"

/* Rows over stop.max_time by default for collisions, at least
 * DIAG_MIN_EVERY steps apart: a sample (an O(N) pass, dust_sim_energy and
 * a flushed line) costs about 0.7 of a step (measured: 274 grains, 1 thread),
 * so the default costs at most 1.4 % of the stepping, and about 0.3 % or
 * less where max_time spans 10^5 steps or more. */
#define DIAG_DEFAULT_ROWS 400
#define DIAG_MIN_EVERY 50

typedef struct diag_file diag_file;

/* The cadence in force: the option when set (0: off), else for collisions
 * max(ceil(max_steps / DIAG_DEFAULT_ROWS), DIAG_MIN_EVERY), max_steps =
 * stop.max_time / dt, and 0 (off) for pairs. */
int64_t diag_every_steps(const proto_run_options *o, const dust_scene *resolved, double dt);

/* Opens DIR/diagnostics.csv.  up_to_step < 0: a fresh run (the file is
 * replaced by a header).  Else keeps the rows of steps <= up_to_step, as
 * above (a missing file starts anew).  -1 with a message. */
int diag_open(diag_file **out, const char *dir, int64_t up_to_step, char *err, size_t errlen);

/* The step of the last row, -1 none. */
int64_t diag_last_step(const diag_file *f);

/* Appends the row of d unless d->step <= diag_last_step (already there).
 * -1 with a message. */
int diag_write(diag_file *f, const dust_diag *d, char *err, size_t errlen);

/* Samples the job and writes the row (diag_write). */
int diag_sample(diag_file *f, const dust_job *job, char *err, size_t errlen);

void diag_close(diag_file **f);

#endif
