/*
 * plot.h -- `dustdem plot ID --out OUT`: the figures of a server's job
 * (docs/diagnostics.md, "Pictures"), drawn by the same libdustreport
 * function as `dustdemd plot DIR` (report_watch_plot) from what the daemon
 * sends: the job's result.json (T_R) and its diagnostics.csv, fetched as
 * `dustdem result ID --diagnostics` does.
 */
#ifndef DUSTDEM_PLOT_H
#define DUSTDEM_PLOT_H

#include <stddef.h>

#include "client.h"
#include "report.h"

/* Fetches and draws.  A failed request: its status, *reply holds the
 * daemon's answer (free it with proto_msg_free in any case).  A request
 * that succeeded: DUSTCLIENT_OK and *rs says whether the figures were
 * drawn (REPORT_EINVAL: the job has no diagnostics.csv, or it is not a
 * collision's; REPORT_ENOPLOT: gnuplot missing or failed), err why not. */
dustclient_status dustdem_plot_job(dustclient *c, const char *id, const char *out, proto_msg *reply,
                                   report_status *rs, char *err, size_t errlen);

#endif
