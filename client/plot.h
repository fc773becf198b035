/*
 * plot.h -- `dustdem plot ID --out OUT`: the figures of a server's job
 * (docs/diagnostics.md, "Pictures"), drawn by the same libdustreport
 * function as `dustdemd plot DIR` (report_watch_plot) from what the daemon
 * sends: the job's result.json (T_R) and its diagnostics.csv, fetched as
 * `dustdem result ID --diagnostics` does.
 *
 * Exit statuses (cli.h): 0 drawn; 1 unreachable, a system error or gnuplot
 * missing/failed; 3 refused (an unknown job, or one without
 * diagnostics.csv, or not a collision's); 4 the job has not finished;
 * 5 it ended failed or cancelled.
 */
#ifndef DUSTDEM_PLOT_H
#define DUSTDEM_PLOT_H

#include "cli.h"

int verb_plot(const args *a);

#endif
