/*
 * report.h -- libdustreport: the report of a campaign (its tables, figures
 * and statistics), written by one function that the client (`dustdem
 * campaign report`, from the daemon's results) and the foreground tool
 * (`dustdemd campaign report`, from the result.json files of an expanded
 * campaign) both call, so the two give the same files for the same runs.
 *
 * Files in the output directory:
 *   runs.csv           one row per run: job (the run id), point, the value of
 *                      every varied key, run (k), seed, state, n_total,
 *                      n_target, n_largest, f_gro, outcome, steps, time (s),
 *                      wall_seconds (s), then from the run's diagnostics.csv
 *                      (report_watch_summarize, watch.h):
 *                      max_compression_length (m, up to the closest
 *                      approach: report_diag_closest), partition_step (the
 *                      step of the row at the decision, or of the last
 *                      row when never decided), kin_share, normal_share,
 *                      sliding_share, rolling_share, twisting_share,
 *                      damping_share (energy / E_kin(0) at that row);
 *                      fields of unfinished runs empty.
 *                      Numbers are the shortest text that reads back as the
 *                      same double, so the file is a function of the runs'
 *                      results alone (wall_seconds is the only column that
 *                      depends on the machine).
 *   summary.csv        one row per point (level "point": N_lar of each run,
 *                      the mean f_gro of its finished runs) and one per group
 *                      (level "group": f_gro,mean over all its finished runs
 *                      with its standard error, the sticking fraction with a
 *                      95 % Wilson interval); same columns for both levels.
 *   report.md          the same as tables for people: per group the layout of
 *                      the study's appendix tables (rows: the x key, columns:
 *                      N_lar of run 1..k, then the mean f_gro), then the
 *                      statistics per group, the counts of unfinished runs
 *                      (shown as such and left out of the statistics), per
 *                      group a table of the maximum compression length and
 *                      the energy partition at the decision (runs with a
 *                      diagnostics.csv), and the figures.
 *   f_gro_vs_v.png     per-point mean f_gro (and each run's f_gro) against
 *                      the x key, one curve per group, f_gro,mean of the group
 *                      as a dashed line; log axis for positive x spanning a
 *                      factor of 3 or more.
 *   f_gro_mean_vs_R.png  f_gro,mean +- SE and the sticking fraction with its
 *                      Wilson interval against the group key.
 *   figures.gp, f_gro_vs_v.dat, f_gro_mean_vs_R.dat  the gnuplot script and
 *                      its data, to restyle the figures.
 *
 * Statistics (docs/model.md §1): f_gro = (N_lar - N_tar)/N_pro per run; the
 * mean over the n finished runs of a group, its standard error s/sqrt(n)
 * with s the sample standard deviation (denominator n - 1; undefined for
 * n < 2); a run sticks when its outcome is "sticking" (f_gro > 0.5); the
 * sticking fraction k/n with the Wilson score interval at z = 1.959964.
 *
 * Figures are drawn by gnuplot (Debian gnuplot-nox), run as a child process
 * with an argument vector (posix_spawnp, never a shell), its output kept in
 * gnuplot.log.  Without gnuplot the tables are still written and
 * REPORT_ENOPLOT says so.
 *
 * Like the other libraries, this one never prints and never exits: it
 * returns a status and fills err.
 */
#ifndef REPORT_REPORT_H
#define REPORT_REPORT_H

#include <stdbool.h>
#include <stddef.h>

#include "campaign.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum report_status {
    REPORT_OK = 0,
    REPORT_EINVAL,  /* a result that does not belong to its run, or is not a result (err names it) */
    REPORT_ENOMEM,
    REPORT_EIO,     /* a file could not be written */
    REPORT_ENOPLOT  /* tables written, figures not: gnuplot missing or failed (err says which) */
} report_status;

const char *report_strerror(report_status st);

/* What is known of one run (runs[i] belongs to campaign run i). */
typedef struct report_run {
    const char *state;        /* the job's state ("done", "running", "queued", "failed", "cancelled";
                                 an expanded campaign: "done", "started", "pending") */
    const char *result_json;  /* its result.json when done, else NULL */
    size_t result_len;
    const char *diagnostics_csv; /* its diagnostics.csv when there is one, else NULL (the columns
                                    max_compression_length .. damping_share stay empty) */
    size_t diagnostics_len;
} report_run;

/* Statistics of a set of finished runs. */
typedef struct report_stats {
    size_t n;                 /* finished runs */
    double mean, se;          /* f_gro,mean and its standard error (NaN when undefined) */
    size_t sticking;          /* runs with outcome "sticking" */
    double fraction;          /* sticking / n (NaN for n = 0) */
    double wilson_lo, wilson_hi; /* 95 % Wilson score interval of the fraction */
} report_stats;

/* The statistics of n values of f_gro; sticking[i] tells whether run i
 * stuck.  NaN entries of f_gro (pair scenes) are left out of the mean. */
void report_stats_compute(const double *f_gro, const bool *sticking, size_t n, report_stats *out);

/* The Wilson score interval of k successes in n trials at z standard
 * deviations (n > 0). */
void report_wilson(size_t k, size_t n, double z, double *lo, double *hi);

/* How a key is labelled for people: "R_agg/r1", "v (m/s)", else the last
 * part of the path with its unit.  Returns buf. */
const char *report_key_label(const proto_campaign_key *k, bool with_unit, char *buf, size_t cap);

typedef struct report_options {
    bool figures;             /* draw the figures (default true) */
    const char *gnuplot;      /* the program (default "gnuplot", found on PATH) */
} report_options;

report_options report_options_default(void);

/* Writes the report of campaign c into out_dir (created if needed) from
 * runs[0 .. c->n_runs).  A result whose scene is not its run's resolved
 * scene is refused (REPORT_EINVAL) before anything is written. */
report_status report_write(const proto_campaign *c, const report_run *runs, const char *out_dir,
                           const report_options *o, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif /* REPORT_REPORT_H */
