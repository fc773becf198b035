/*
 * plot.c -- `dustdem plot ID --out OUT` (plot.h).
 */
#include "plot.h"

#include <stdio.h>
#include <string.h>

#include "report.h"
#include "watch.h"

int verb_plot(const args *a)
{
    const char *id = a->operand[0];
    dustclient *c;
    int rc = dustdem_connect(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = dustclient_result_diagnostics(c, id, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = dustdem_report(a->verb, st, &rep, err);
        if (st == DUSTCLIENT_ESERVER && rep.code == PROTO_E_CONFLICT)
            rc = EXIT_ENDED;
    } else if (rep.diagnostics_csv == NULL) {
        fprintf(stderr, "dustdem plot: job '%s' has no diagnostics.csv (diagnostics off, or a daemon too old to send "
                        "it)\n",
                id);
        rc = EXIT_REFUSED;
    } else {
        report_watch_info info;
        const char *res = rep.result_json != NULL ? rep.result_json : "";
        report_status rs = report_watch_info_from_result(res, strlen(res), &info, err, sizeof err);
        if (rs == REPORT_OK) {
            char title[sizeof info.title];
            snprintf(title, sizeof title, "job %.60s, %.90s", id, info.title);
            memcpy(info.title, title, sizeof title);
            report_options o = report_options_default();
            rs = report_watch_plot(rep.diagnostics_csv, strlen(rep.diagnostics_csv), &info, a->out, &o, err,
                                   sizeof err);
        }
        if (rs != REPORT_OK) {
            fprintf(stderr, "dustdem plot: job '%s': %s\n", id, err);
            rc = rs == REPORT_EINVAL ? EXIT_REFUSED : EXIT_UNREACHABLE;
        } else {
            printf("%s/energy.png\n%s/compression.png\n%s/coordination.png\n", a->out, a->out, a->out);
        }
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}
