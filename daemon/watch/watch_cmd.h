/*
 * watch_cmd.h -- `dustdemd plot` and `dustdemd render`: pictures of a run
 * folder (docs/diagnostics.md, "Pictures").
 *
 *   dustdemd plot DIR --out OUT
 *       energy.png, compression.png, coordination.png from
 *       DIR/diagnostics.csv (libdustreport's report_watch_plot, the same
 *       function `dustdem plot ID` calls); T_R from DIR/result.json, or
 *       from the run's first checkpoint while it runs.
 *   dustdemd render DIR --out OUT [--at T1,T2,...]
 *       cross-sections through the collision axis of the states DIR has
 *       (DIR/snapshots/snapshot-STEP.h5, the first and the newest checkpoint), one
 *       render-<step>.png per state and render-grid.png of all of them;
 *       --at (us) picks for each time the state nearest to it.
 *
 * Exit statuses (exit_status.h): 0 done, 1 system error or gnuplot
 * missing/failed, 2 usage error or a folder without what is needed.
 */
#ifndef DAEMON_WATCH_CMD_H
#define DAEMON_WATCH_CMD_H

int plot_main(int argc, char **argv);
int render_main(int argc, char **argv);

#endif
