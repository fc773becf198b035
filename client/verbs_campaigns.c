/*
 * verbs_campaigns.c -- dustdem's campaign verbs: campaign submit, status,
 * report (the definition and every finished run's result handed to
 * report_write, report/report.h), list and cancel; shaped as the job verbs
 * are (verbs_jobs.c).  Declared in cli.h; named by the table `verbs`
 * (options.c).
 */
#define _POSIX_C_SOURCE 200809L

#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "campaign.h"
#include "report.h"

int verb_campaign_submit(const args *a)
{
    const char *path = a->operand[0];
    size_t len = 0;
    char *text;
    dustclient *c;
    int rc = dustdem_file_and_client(a, &text, &len, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = dustclient_campaign_submit(c, text, len, (int)a->priority, &rep, err, sizeof err);
    free(text);
    if (st == DUSTCLIENT_EINVAL) {
        fprintf(stderr, "dustdem %s: %s: %s\n", a->verb, path, err);
        rc = EXIT_USAGE;
    } else if (st != DUSTCLIENT_OK) {
        rc = dustdem_report(a->verb, st, &rep, err);
    } else {
        printf("%s\n", rep.campaign);
        fflush(stdout);
        fprintf(stderr, "dustdem campaign submit: campaign %s %s: %" PRId64 " runs (%s)\n", rep.campaign,
                rep.existing ? "already known, nothing new created" : "submitted", rep.n_campaign_runs,
                proto_state_name(rep.state));
    }
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

/* The reply's runs must be the campaign's, in its order. */
static bool runs_match(const proto_msg *m)
{
    const proto_campaign *d = m->definition;
    if (d != NULL && d->search.on) { /* a threshold search lists its chosen slots, each a run of the file */
        if (m->n_runs > d->n_runs || m->n_groups > d->n_points)
            return false;
        for (size_t i = 0; i < m->n_runs; i++) {
            const proto_campaign_run *r = proto_campaign_find_run(d, m->runs[i].job);
            if (r == NULL || (int64_t)r->point != m->runs[i].point || (int64_t)r->run != m->runs[i].run)
                return false;
        }
        for (size_t g = 0; g < m->n_groups; g++)
            if (m->groups[g].point < 0 || (size_t)m->groups[g].point >= d->n_points)
                return false;
        return true;
    }
    if (d == NULL || m->n_runs != d->n_runs)
        return false;
    for (size_t i = 0; i < m->n_runs; i++)
        if (strcmp(m->runs[i].job, d->runs[i].id) != 0)
            return false;
    return true;
}

dustclient_status send_campaign_status(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    dustclient_status st = dustclient_campaign_status(c, a->operand[0], rep, err, errlen);
    if (st == DUSTCLIENT_OK && !runs_match(rep)) {
        snprintf(err, errlen, "the daemon's runs are not those of the campaign's definition");
        return DUSTCLIENT_EPROTO;
    }
    return st;
}

int show_campaign_status(const args *a, const proto_msg *rep)
{
    if (a->json)
        dustdem_print_json(rep);
    else
        print_campaign_status(rep);
    return EXIT_OKAY;
}

int verb_campaign_report(const args *a)
{
    dustclient *c;
    int rc = dustdem_connect(a->verb, &c);
    if (rc != EXIT_OKAY)
        return rc;
    proto_msg rep;
    char err[2048];
    dustclient_status st = send_campaign_status(c, a, &rep, err, sizeof err);
    if (st != DUSTCLIENT_OK) {
        rc = dustdem_report(a->verb, st, &rep, err);
        proto_msg_free(&rep);
        dustclient_destroy(&c);
        return rc;
    }
    /* report_write takes one entry per run of the definition: a threshold search's status lists its chosen
     * slots only, each put at its slot (the others "unchosen") */
    const proto_campaign *d = rep.definition;
    size_t n = d->n_runs, done = 0;
    report_run *runs = calloc(n + 1, sizeof *runs);
    char **texts = calloc(n + 1, sizeof *texts);
    char **diags = calloc(n + 1, sizeof *diags); /* each run's diagnostics.csv (report columns) */
    if (runs == NULL || texts == NULL || diags == NULL) {
        fprintf(stderr, "dustdem %s: out of memory\n", a->verb);
        rc = EXIT_UNREACHABLE;
    }
    for (size_t i = 0; rc == EXIT_OKAY && i < n; i++)
        runs[i].state = "unchosen";
    for (size_t k = 0; rc == EXIT_OKAY && k < rep.n_runs; k++) {
        const proto_campaign_run *slot = d->search.on ? proto_campaign_find_run(d, rep.runs[k].job) : &d->runs[k];
        size_t i = (size_t)(slot - d->runs); /* runs_match checked every id */
        runs[i].state = proto_state_name(rep.runs[k].state);
        if (rep.runs[k].state != PROTO_STATE_DONE)
            continue;
        proto_msg res;
        st = dustclient_result_diagnostics(c, rep.runs[k].job, &res, err, sizeof err);
        if (st != DUSTCLIENT_OK) {
            rc = dustdem_report(a->verb, st, &res, err);
        } else {
            texts[i] = res.result_json; /* taken from the reply */
            res.result_json = NULL;
            runs[i].result_json = texts[i];
            runs[i].result_len = strlen(texts[i]);
            diags[i] = res.diagnostics_csv; /* NULL: none */
            res.diagnostics_csv = NULL;
            runs[i].diagnostics_csv = diags[i];
            runs[i].diagnostics_len = diags[i] != NULL ? strlen(diags[i]) : 0;
            done++;
        }
        proto_msg_free(&res);
    }
    if (rc == EXIT_OKAY) {
        report_options o = report_options_default();
        o.figures = !a->no_figures;
        report_status rs = report_write(rep.definition, runs, a->out, &o, err, sizeof err);
        if ((rs == REPORT_OK || rs == REPORT_ENOPLOT) && d->search.on)
            printf("campaign %s: %zu of %zu runs finished; report in %s (report.md, runs.csv, threshold.csv%s%s)\n",
                   rep.campaign, done, rep.n_runs, a->out, d->search.pooled ? ", pooled.csv" : "",
                   rs == REPORT_OK && o.figures ? ", search_p<group>.png, threshold.png" : "");
        else if (rs == REPORT_OK || rs == REPORT_ENOPLOT)
            printf("campaign %s: %zu of %zu runs finished; report in %s (report.md, runs.csv, summary.csv%s)\n",
                   rep.campaign, done, rep.n_runs, a->out,
                   rs == REPORT_OK && o.figures ? ", f_gro_vs_v.png, f_gro_mean_vs_R.png" : "");
        if (rs != REPORT_OK) {
            fprintf(stderr, "dustdem %s: %s\n", a->verb, err);
            rc = EXIT_UNREACHABLE;
        }
    }
    for (size_t i = 0; texts != NULL && i < n; i++)
        free(texts[i]);
    free(texts);
    for (size_t i = 0; diags != NULL && i < n; i++)
        free(diags[i]);
    free(diags);
    free(runs);
    proto_msg_free(&rep);
    dustclient_destroy(&c);
    return rc;
}

dustclient_status send_campaign_list(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    (void)a;
    return dustclient_campaign_list(c, rep, err, errlen);
}

int show_campaign_list(const args *a, const proto_msg *rep)
{
    if (a->json) {
        dustdem_print_json(rep);
        return EXIT_OKAY;
    }
    printf("%-24s %-9s %6s %6s %8s %7s %7s %10s  %s\n", "CAMPAIGN", "STATE", "RUNS", "DONE", "RUNNING", "QUEUED",
           "FAILED", "CANCELLED", "SUBMITTED");
    for (size_t i = 0; i < rep->n_campaigns; i++) {
        const proto_campaign_summary *x = &rep->campaigns[i];
        char w[48];
        printf("%-24s %-9s %6" PRId64 " %6" PRId64 " %8" PRId64 " %7" PRId64 " %7" PRId64 " %10" PRId64 "  %s\n",
               x->campaign, proto_state_name(x->state), x->runs, x->done, x->running, x->queued, x->failed,
               x->cancelled, dustdem_when(w, sizeof w, x->submitted));
    }
    return EXIT_OKAY;
}

dustclient_status send_campaign_cancel(dustclient *c, const args *a, proto_msg *rep, char *err, size_t errlen)
{
    return dustclient_campaign_cancel(c, a->operand[0], rep, err, errlen);
}

int show_campaign_cancel(const args *a, const proto_msg *rep)
{
    (void)a;
    printf("%s %s (%" PRId64 " of %" PRId64 " runs cancelled)\n", rep->campaign, proto_state_name(rep->state),
           rep->cancelled, rep->n_campaign_runs);
    return EXIT_OKAY;
}
