/*
 * watch.h -- libdustreport's pictures of one collision: its diagnostics
 * time series (DIR/diagnostics.csv, docs/diagnostics.md) read back and
 * drawn by gnuplot, for `dustdemd plot DIR` and `dustdem plot ID` alike
 * (the same function, so both give the same files for the same run), and
 * the gnuplot runner that `dustdemd render` uses too.
 *
 * Files of report_watch_plot in the output directory:
 *   energy.png        the kinetic energy and the energy dissipated so far by
 *                     each channel (normal, sliding, rolling, twisting,
 *                     damping) and in all, in units of the initial kinetic
 *                     energy, against t/T_R
 *   compression.png   the compression length (solid up to the closest
 *                     approach, dashed after it) and the separation of the
 *                     target's and projectile's centres of mass, um, against
 *                     t/T_R
 *   coordination.png  the mean coordination number and the contacts
 *                     between target and projectile grains against t/T_R
 *   diagnostics.dat, plots.gp  the data (t/T_R first) and the script, to
 *                     restyle the figures (gnuplot plots.gp in the folder)
 *
 * Like the rest of the library: no printing, no exit; a status and err.
 */
#ifndef REPORT_WATCH_H
#define REPORT_WATCH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "report.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The columns of diagnostics.csv this library reads (others are ignored). */
enum {
    RW_STEP,
    RW_T,
    RW_CONTACTS,
    RW_CONTACTS_BETWEEN,
    RW_COORDINATION,
    RW_COMPRESSION,
    RW_SEPARATION,
    RW_E_KIN,
    RW_E_NORMAL,
    RW_E_SLIDING,
    RW_E_ROLLING,
    RW_E_TWISTING,
    RW_E_DAMPING,
    RW_NCOL
};

/* The column names, in enum order. */
extern const char *const report_diag_columns[RW_NCOL];

typedef struct report_diag {
    size_t n;        /* rows */
    double (*row)[RW_NCOL];
} report_diag;

/* Parses diagnostics.csv text (len bytes; need not end in NUL).  Refuses,
 * naming the line and column, a header that lacks a column above, a row
 * with another number of fields or a field that is not a number, and
 * steps that do not increase.  An empty table (header only) is fine. */
report_status report_diag_parse(const char *csv, size_t len, report_diag *out, char *err, size_t errlen);
void report_diag_free(report_diag *d);

/* What the figures need besides the series. */
typedef struct report_watch_info {
    double t_r;        /* T_R = R_agg / v, s (> 0) */
    double r1;         /* monomer radius, m (NaN: unknown) */
    char title[160];   /* names the run in the figures' titles */
} report_watch_info;

/* T_R and r1 from a result.json (scene.setup.crossing_radius /
 * scene.setup.relative_velocity, materials[0].radius); REPORT_EINVAL when
 * it is not a collision's result. */
report_status report_watch_info_from_result(const char *result_json, size_t len, report_watch_info *out, char *err,
                                            size_t errlen);

/* Writes the three figures (above) of the series into out_dir (created if
 * needed).  REPORT_EINVAL for a series of no rows or a bad info,
 * REPORT_ENOPLOT when gnuplot is missing or fails (data and script are
 * written first). */
report_status report_watch_plot(const char *csv, size_t len, const report_watch_info *info, const char *out_dir,
                                const report_options *o, char *err, size_t errlen);

/* The row of the closest approach: the smallest separation (the first
 * such row).  Past it compression_length stops measuring a compression
 * when grains have changed sides: a projectile grain left on the target
 * stretches the projectile's extent across the gap, so W_T + W_P - W grows
 * with the distance between the receding aggregates. */
size_t report_diag_closest(const report_diag *d);

/* The summary of a run for the campaign report: the largest compression
 * length up to the closest approach (report_diag_closest) and the energy
 * partition at the row of the decision (the last
 * row with step <= decision_step; decision_step < 0: the last row), each
 * channel's dissipation and the kinetic energy as a share of the first
 * row's kinetic energy. */
typedef struct report_watch_summary {
    double max_compression;   /* m, over the rows up to the closest approach */
    int64_t closest_step;     /* the step of the closest approach */
    int64_t step;             /* the step of the partition's row */
    double kin, normal, sliding, rolling, twisting, damping; /* / E_kin(0) */
} report_watch_summary;

report_status report_watch_summarize(const report_diag *d, int64_t decision_step, report_watch_summary *out,
                                     char *err, size_t errlen);

/* mkdir -p; 0 or -1 with errno. */
int report_mkdir_p(const char *dir);

/* Runs `program script` in absdir (its output into absdir/gnuplot.log, kept
 * on failure) and checks that each of the n files pngs[] (relative to
 * absdir) was written.  REPORT_ENOPLOT with the reason. */
report_status report_gnuplot_run(const char *program, const char *absdir, const char *script,
                                 const char *const *pngs, size_t n, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif /* REPORT_WATCH_H */
