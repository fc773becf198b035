/*
 * print.c -- what dustdem prints on stdout: UTC times (thousands
 * separators: libdustcli), a job's progress line, the job table of status
 * and list, one job in detail, a result's summary, a campaign's status
 * table, and a reply as the daemon sent it (--json).  Used by the verbs
 * (verbs_jobs.c, verbs_campaigns.c); declared in cli.h.
 */
#define _POSIX_C_SOURCE 200809L

#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "dustcli.h"
#include "campaign.h"
#include "json.h"
#include "report.h"
#include "result.h"

char *dustdem_when(char *buf, size_t cap, double unix_s)
{
    if (!isfinite(unix_s)) {
        snprintf(buf, cap, "--");
        return buf;
    }
    time_t t = (time_t)unix_s;
    struct tm tm;
    gmtime_r(&t, &tm);
    strftime(buf, cap, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return buf;
}

static const char *count_or_dash(char *buf, size_t cap, int64_t v)
{
    if (v == PROTO_NONE) {
        snprintf(buf, cap, "--");
        return buf;
    }
    return cli_thousands(buf, cap, v);
}

/* The step a decision can first end a running job at, PROTO_NONE when
 * there is none to tell (not running, or it does not stop once decided). */
static int64_t decidable_step_of(const proto_job_status *j)
{
    return j->state == PROTO_STATE_RUNNING ? j->decidable_step : PROTO_NONE;
}

/* "running  41.7%  step 12,510/30,000  1,820 steps/s  decidable from t
 *  2.1e-07 s (ETA 1m02s), at the latest ETA 2m41s  N_lar 800" */
void dustdem_progress_text(char *buf, size_t cap, const proto_job_status *j)
{
    char step[32], maxs[32], rate[32] = "--", eta[160], nlar[32];
    cli_thousands(step, sizeof step, j->step);
    count_or_dash(maxs, sizeof maxs, j->max_steps);
    if (!isnan(j->steps_per_s))
        cli_thousands(rate, sizeof rate, (int64_t)llround(j->steps_per_s));
    proto_format_eta(eta, sizeof eta, j->step, decidable_step_of(j), j->decidable_time, j->eta_decidable_s,
                     j->eta_s);
    count_or_dash(nlar, sizeof nlar, j->n_largest);
    snprintf(buf, cap, "%-9s %5.1f%%  step %s/%s  %s steps/s  %s  N_lar %s", proto_state_name(j->state),
             100.0 * j->fraction, step, maxs, rate, eta, nlar);
}

void print_job_table(const proto_msg *m)
{
    printf("%-24s %-9s %6s %14s %10s %9s %8s %8s  %s\n", "JOB", "STATE", "DONE", "STEP", "STEPS/S", "DECIDABLE",
           "ETA", "N_LAR", "NAME");
    for (size_t i = 0; i < m->n_jobs; i++) {
        const proto_job_status *j = &m->jobs[i];
        char step[32], rate[32] = "--", first[32] = "--", eta[32], nlar[32];
        cli_thousands(step, sizeof step, j->step);
        if (!isnan(j->steps_per_s))
            cli_thousands(rate, sizeof rate, (int64_t)llround(j->steps_per_s));
        int64_t at = decidable_step_of(j);
        if (at != PROTO_NONE && j->step >= at)
            snprintf(first, sizeof first, "checking");
        else if (at != PROTO_NONE)
            proto_format_duration(first, sizeof first, j->eta_decidable_s);
        proto_format_duration(eta, sizeof eta, j->eta_s);
        count_or_dash(nlar, sizeof nlar, j->n_largest);
        printf("%-24s %-9s %5.1f%% %14s %10s %9s %8s %8s  %s\n", j->job, proto_state_name(j->state),
               100.0 * j->fraction, step, rate, first, eta, nlar, j->name);
    }
    if (m->more > 0)
        printf("(%" PRId64 " more)\n", m->more);
}

void print_job_detail(const proto_job_status *j)
{
    char line[384], a[48], b[48], c[48];
    dustdem_progress_text(line, sizeof line, j);
    printf("job          %s%s%s%s\n", j->job, j->name[0] ? "  (name \"" : "", j->name, j->name[0] ? "\")" : "");
    printf("state        %s\n", line);
    printf("particles    %s   contacts %s   priority %" PRId64 "\n", count_or_dash(a, sizeof a, j->n_particles),
           cli_thousands(b, sizeof b, j->contacts), j->priority);
    printf("time         %.6g s of %.6g s\n", j->time, j->max_time);
    if (j->decidable_step != PROTO_NONE) {
        char tail[64] = "";
        if (j->state == PROTO_STATE_RUNNING && j->step >= j->decidable_step)
            snprintf(tail, sizeof tail, "; passed, the rule is checking");
        else if (j->state == PROTO_STATE_RUNNING)
            snprintf(tail, sizeof tail, "; ETA %s", proto_format_duration(c, sizeof c, j->eta_decidable_s));
        printf("decidable    from t %.6g s (step %s), the earliest the stopping rule can decide%s\n",
               j->decidable_time, cli_thousands(a, sizeof a, j->decidable_step), tail);
    }
    if (j->checkpoint_step != PROTO_NONE)
        printf("checkpoint   step %s at %s\n", cli_thousands(a, sizeof a, j->checkpoint_step),
               dustdem_when(b, sizeof b, j->checkpoint_time));
    else
        printf("checkpoint   none yet\n");
    if (j->resumed_step != PROTO_NONE)
        printf("resumed      from step %s after a daemon restart\n", cli_thousands(a, sizeof a, j->resumed_step));
    printf("submitted    %s   started %s   finished %s\n", dustdem_when(a, sizeof a, j->submitted),
           dustdem_when(b, sizeof b, j->started), dustdem_when(c, sizeof c, j->finished));
    printf("wall time    %s\n", proto_format_duration(a, sizeof a, j->wall_seconds));
    if (j->message[0])
        printf("note         %s\n", j->message);
}

/* Prints a reply as the daemon sent it (--json). */
void dustdem_print_json(const proto_msg *m)
{
    char err[512];
    size_t len;
    char *t = proto_encode(m, &len, err, sizeof err);
    if (t != NULL)
        printf("%s\n", t);
    else
        fprintf(stderr, "dustdem: cannot encode the reply: %s\n", err);
    free(t);
}

void print_result_summary(const proto_msg *m)
{
    const proto_result_summary *r = &m->result;
    char nlar[32], ntot[32], steps[32], wall[32];
    cli_thousands(nlar, sizeof nlar, r->n_largest);
    cli_thousands(ntot, sizeof ntot, r->n_total);
    cli_thousands(steps, sizeof steps, r->steps);
    printf("job           %s\n", m->job);
    printf("outcome       %s (N_lar %s of %s, f_gro %.6g)\n", proto_outcome_name(r->outcome), nlar, ntot, r->f_gro);
    printf("fragments     %" PRId64 "", r->n_fragments);
    for (size_t i = 0; i < r->n_fragment_sizes && i < 5; i++)
        printf("%s%" PRId64, i == 0 ? " (sizes " : ", ", r->fragments[i]);
    printf("%s\n", r->n_fragment_sizes == 0 ? "" : (r->n_fragment_sizes > 5 ? ", ...)" : ")"));
    printf("stopped       at t = %.6g s after %s steps\n", r->time, steps);
    double scale = proto_energy_scale(&r->energy_initial, &r->energy_final);
    if (scale > 0)
        printf("energy drift  %.4g J (%.3g of the run's largest energy scale, %.4g J)\n", r->energy_drift,
               r->energy_drift / scale, scale);
    else
        printf("energy drift  %.4g J\n", r->energy_drift);
    printf("wall time     %s\n", proto_format_duration(wall, sizeof wall, r->wall_seconds));
}

/* The groups of a threshold search: runs used, x_c with its 68 % interval, stopped or not. */
static void print_search_groups(const proto_msg *m)
{
    const proto_campaign *d = m->definition;
    const proto_campaign_search *s = &d->search;
    char lo[40], hi[40], tg[40], pr[40];
    printf("search %s in [%s, %s]: threshold at P(success) = %s, budget %zu runs per group, batch %zu, precision "
           "%s after at least %zu runs\n\n",
           s->key, proto_json_format_double(lo, sizeof lo, s->lo), proto_json_format_double(hi, sizeof hi, s->hi),
           proto_json_format_double(tg, sizeof tg, s->target), s->budget, s->batch,
           proto_json_format_double(pr, sizeof pr, s->precision), s->min_runs);
    printf("%-5s %-28s %7s %8s %10s %20s %8s  %s\n", "group", "point", "runs", "finished", "x_c", "68 % interval",
           "sd", "state");
    for (size_t g = 0; g < m->n_groups; g++) {
        const proto_search_group *o = &m->groups[g];
        char pt[600], used[32], xc[40] = "--", ci[96] = "--", sd[40] = "--", a[40], b[40];
        proto_campaign_point_text(d, (size_t)o->point, pt, sizeof pt);
        snprintf(used, sizeof used, "%" PRId64 "/%zu", o->runs, s->budget);
        if (!isnan(o->x_c)) {
            snprintf(xc, sizeof xc, "%.5g", o->x_c);
            snprintf(a, sizeof a, "%.4g", o->ci68_lo);
            snprintf(b, sizeof b, "%.4g", o->ci68_hi);
            snprintf(ci, sizeof ci, "[%s, %s]", a, b);
            snprintf(sd, sizeof sd, "%.3g", o->x_sd);
        }
        const char *state = !o->stopped ? "searching"
                            : strcmp(o->phase, "precision") == 0 ? (o->done ? "stopped: precision reached"
                                                                            : "stopping: precision reached")
                                                                 : (o->done ? "stopped: budget spent"
                                                                            : "stopping: budget spent");
        printf("p%-4" PRId64 " %-28.28s %7s %8" PRId64 " %10s %20s %8s  %s\n", o->point, pt, used, o->finished, xc,
               ci, sd, state);
    }
}

/* The groups of a grid campaign: runs per state, f_gro,mean so far. */
static void print_grid_groups(const proto_msg *m)
{
    const proto_campaign *d = m->definition;
    char label[96];
    if (d->group_key >= 0)
        report_key_label(&d->keys[d->group_key], false, label, sizeof label);
    else
        snprintf(label, sizeof label, "runs");
    printf("%-12s %5s %5s %8s %7s %7s %10s   %s\n", label, "runs", "done", "running", "queued", "failed",
           "cancelled", "f_gro,mean so far (finished runs)");
    size_t groups = d->group_key >= 0 ? d->keys[d->group_key].n_values : 1;
    double *f = malloc((m->n_runs + 1) * sizeof *f);
    bool *stuck = malloc((m->n_runs + 1) * sizeof *stuck);
    for (size_t g = 0; f != NULL && stuck != NULL && g < groups; g++) {
        int64_t c[PROTO_STATE_COUNT] = {0}, total = 0;
        size_t k = 0;
        for (size_t i = 0; i < m->n_runs; i++) {
            size_t p = d->runs[i].point;
            if (d->group_key >= 0 && d->point_values[p * d->n_keys + (size_t)d->group_key] != g)
                continue;
            const proto_run_status *r = &m->runs[i];
            total++;
            c[r->state]++;
            if (r->state == PROTO_STATE_DONE && !isnan(r->f_gro)) {
                f[k] = r->f_gro;
                stuck[k++] = strcmp(r->outcome, "sticking") == 0;
            }
        }
        report_stats st;
        report_stats_compute(f, stuck, k, &st);
        char v[64] = "all", fg[96] = "--";
        if (d->group_key >= 0) {
            double x = d->keys[d->group_key].numbers[g];
            if (!isnan(x))
                proto_json_format_double(v, sizeof v, x);
            else
                snprintf(v, sizeof v, "%s", d->keys[d->group_key].values[g]);
        }
        if (k >= 2)
            snprintf(fg, sizeof fg, "%.3f +- %.3f (%zu)", st.mean, st.se, k);
        else if (k == 1)
            snprintf(fg, sizeof fg, "%.3f (1)", st.mean);
        printf("%-12s %5" PRId64 " %5" PRId64 " %8" PRId64 " %7" PRId64 " %7" PRId64 " %10" PRId64 "   %s\n", v,
               total, c[PROTO_STATE_DONE], c[PROTO_STATE_RUNNING], c[PROTO_STATE_QUEUED], c[PROTO_STATE_FAILED],
               c[PROTO_STATE_CANCELLED], fg);
    }
    free(f);
    free(stuck);
}

void print_campaign_status(const proto_msg *m)
{
    const proto_campaign *d = m->definition;
    int64_t n[PROTO_STATE_COUNT] = {0};
    for (size_t i = 0; i < m->n_runs; i++)
        n[m->runs[i].state]++;
    char when_s[48];
    printf("campaign %s  %s  submitted %s\n", m->campaign, proto_state_name(m->state),
           dustdem_when(when_s, sizeof when_s, m->submitted));
    printf("%zu runs: %" PRId64 " done, %" PRId64 " running, %" PRId64 " queued, %" PRId64 " failed, %" PRId64
           " cancelled\n\n",
           m->n_runs, n[PROTO_STATE_DONE], n[PROTO_STATE_RUNNING], n[PROTO_STATE_QUEUED], n[PROTO_STATE_FAILED],
           n[PROTO_STATE_CANCELLED]);
    if (d->search.on)
        print_search_groups(m);
    else
        print_grid_groups(m);
    char eta[32], left[32];
    if (isnan(m->cost_per_particle_step))
        printf("\nETA          -- (no job has finished on this server yet: the cost model is not calibrated)\n");
    else
        printf("\nETA          %s: %s of work left over %" PRId64 " worker%s (cost model: %.3g s per particle-step, "
               "from %" PRId64 " job%s done on this server)\n",
               proto_format_duration(eta, sizeof eta, m->eta_s), proto_format_duration(left, sizeof left, m->remaining_s),
               m->workers, m->workers == 1 ? "" : "s", m->cost_per_particle_step, m->calibrated_on,
               m->calibrated_on == 1 ? "" : "s");
}
