/*
 * campaign_cmd.h -- `dustdemd campaign`: campaigns without a daemon (a
 * laptop, a Slurm array).  Campaign files: proto/campaign.h; the report:
 * report/report.h.
 *
 *   dustdemd campaign expand FILE.json --out DIR
 *       validates the campaign (every point) and writes DIR/campaign.json
 *       (the file as given), DIR/<run-id>/scene.json for every run and
 *       DIR/runs.txt (the run ids, one per line, in campaign order: line
 *       i + 1 is array task i).  Each scene is runnable with
 *         dustdemd run DIR/<id>/scene.json --out DIR/<id> --resume-or-start
 *       A DIR that holds another campaign, or a scene that differs from
 *       the one a run would get, is refused before anything is written;
 *       expanding the same campaign again changes nothing.
 *   dustdemd campaign report DIR --out REPORT [--no-figures]
 *       reads DIR/campaign.json and every DIR/<id>/result.json and writes
 *       the report (report_write) into REPORT.  A run without result.json
 *       is "started" when its folder holds checkpoints, else "pending".
 *
 * Exit statuses (exit_status.h): 0 done; 1 system error, or the figures
 * could not be drawn (the tables are written); 2 usage error, a refused
 * campaign file or a result that is not its run's.
 */
#ifndef DAEMON_CAMPAIGN_CMD_H
#define DAEMON_CAMPAIGN_CMD_H

#include "exit_status.h"

/* argv[0] is "campaign". */
int campaign_main(int argc, char **argv);

#endif /* DAEMON_CAMPAIGN_CMD_H */
