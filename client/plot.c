/*
 * plot.c -- `dustdem plot ID --out OUT` (plot.h).
 */
#include "plot.h"

#include <stdio.h>
#include <string.h>

#include "watch.h"

dustclient_status dustdem_plot_job(dustclient *c, const char *id, const char *out, proto_msg *reply,
                                   report_status *rs, char *err, size_t errlen)
{
    *rs = REPORT_OK;
    dustclient_status st = dustclient_result_diagnostics(c, id, reply, err, errlen);
    if (st != DUSTCLIENT_OK)
        return st;
    if (reply->diagnostics_csv == NULL) {
        snprintf(err, errlen, "job '%s' has no diagnostics.csv (diagnostics off, or a daemon too old to send it)", id);
        *rs = REPORT_EINVAL;
        return DUSTCLIENT_OK;
    }
    report_watch_info info;
    char msg[512];
    const char *res = reply->result_json != NULL ? reply->result_json : "";
    if ((*rs = report_watch_info_from_result(res, strlen(res), &info, msg, sizeof msg)) != REPORT_OK) {
        snprintf(err, errlen, "job '%s': %s", id, msg);
        return DUSTCLIENT_OK;
    }
    char title[sizeof info.title];
    snprintf(title, sizeof title, "job %.60s, %.90s", id, info.title);
    memcpy(info.title, title, sizeof title);
    report_options o = report_options_default();
    *rs = report_watch_plot(reply->diagnostics_csv, strlen(reply->diagnostics_csv), &info, out, &o, err, errlen);
    return DUSTCLIENT_OK;
}
