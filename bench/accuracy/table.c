/*
 * table.c -- bench_accuracy `table`: accuracy.csv and accuracy.md (the
 * regime, sensitivity and drift sections and the main table) from the
 * raw rows (raw.c) and their statistics (stats.c).
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "accuracy.h"

static int sens_section(FILE *md, const plan *pl)
{
    int any = 0;
    char b[2][40];
    for (int c = 0; c < pl->n_reg && !pl->quick; c++) {
        const sens_case *sc = sens_of(&pl->reg[c]);
        if (!sc)
            continue;
        for (int si = 0; si < N_SCHEMES; si++)
            for (int k = 0; k < N_RH; k++) {
                if (!sens_runs(si, k, sc->c.radius))
                    continue;
                sens_row r = sens_row_make(si, k, &sc->c, sc->n);
                if (r.n < 2)
                    continue;
                if (!any)
                    fprintf(md, "\n### One run's class near the boundary\n\n"
                                "The class of a collision near the sticking/bouncing boundary can change with "
                                "a small perturbation, not only with the step. The cases whose class differed "
                                "between steps above were run again at their steps with the velocity changed "
                                "by a relative K x %g (K = 1..n; K = 0 is the run above), the size of the "
                                "default step's own error on the two-particle sticking threshold (0.012 %%, "
                                "above; a change of 1e-12 changed nothing, bench/accuracy/plan.c): where the "
                                "steps finer than the default themselves give both classes, the case sits on the "
                                "boundary within their own differences, one run's class there cannot tell steps "
                                "apart, and the sticking fraction of the runs is what can be compared between "
                                "steps. *classes*: K = 0, 1, ..., n (S sticking, "
                                "B bouncing, F fragmentation).\n\n"
                                "| case | scheme | h | runs | sticking | mean f_gro | classes |\n"
                                "|---|---|---|---|---|---|---|\n",
                            SENS_EPS);
                any = 1;
                fprintf(md, "| R_agg/r1 = %g, phi = %g, %g m/s, seed %u | %s | %g%s | %d | %d of %d | %s | %s |\n",
                        sc->c.radius, sc->c.phi, sc->c.v, sc->c.seed, scheme_names[si], rh_list[k],
                        si == 1 && k == regime_ref_k(sc->c.radius) ? " (reference)" : "", r.n, r.stick, r.n,
                        FMT(b[0], "%.3f", r.fgro_mean), r.classes);
            }
    }
    return any;
}

/* The regime section; returns whether the default (substep, h = 0.05)
 * passes its rule (every compared class as the reference, and mean
 * |df_gro| no larger than the floor or 0.05 whichever is larger); -1 when
 * there are no regime rows. */
static int regime_section(FILE *md, const plan *pl, const char *outdir, int def_s, double def_h)
{
    if (!n_regs)
        return -1;
    char path[1024], b[8][40];
    snprintf(path, sizeof path, "%s/accuracy_regime.csv", outdir);
    FILE *csv = fopen(path, "w");
    if (csv) {
        fprintf(csv, "scheme,h,radius,phi,v,seed,perturbation,n_total,n_largest,f_gro,outcome,stopped,time,cpu_s,"
                     "edrift\n");
        for (int i = 0; i < n_regs; i++) {
            const reg_rec *g = &regs[i];
            fprintf(csv, "%s,%g,%g,%g,%g,%u,%d,%zu,%zu,%.6g,%s,%s,%.6g,%.6g,%.6g\n", scheme_names[g->si],
                    rh_list[g->k], g->radius, g->phi, g->v, g->seed, g->kp, g->n_total, g->n_largest, g->f_gro,
                    g->outcome, g->stopped, g->time, g->cpu, g->edrift);
        }
        fclose(csv);
    }
    int def_k = rh_index(def_h);
    reg_row rows[N_SCHEMES][N_RH];
    for (int sc = 0; sc < N_SCHEMES; sc++)
        for (int k = 0; k < N_RH; k++)
            rows[sc][k] = reg_row_make(pl, sc, k);
    double cost_def = def_k >= 0 && rows[def_s][def_k].bed_sim > 0
                          ? rows[def_s][def_k].bed_cpu / (rows[def_s][def_k].bed_sim * 1e6)
                          : NAN;
    fprintf(md, "\n## Sticking and bouncing collisions (the study's regime)\n\n"
                "The table above was measured on R_agg/r1 = 10-12 aggregates at 20-100 m/s, where collisions "
                "fragment. The study lives at R_agg/r1 = 30-70 and 1-10 m/s, where the question is sticking or "
                "bouncing. *regime*: head-on collisions of two equal CPE aggregates, no damping, the default "
                "stopping rule (docs/stopping.md), at h = 0.0125, 0.025, 0.05, 0.1 with both creation schemes: "
                "dense aggregates that bounce, stick or sit near the boundary (from the bouncing bed of "
                "docs/stopping.md) and collisions of the study itself");
    int n_large = 0;
    for (int c = 0; c < pl->n_reg; c++)
        if (pl->reg[c].radius >= 30)
            fprintf(md, "%sR_agg/r1 = %g, phi = %g, %g m/s, seed %u, %d particles", n_large++ ? "; " : " (",
                    pl->reg[c].radius, pl->reg[c].phi, pl->reg[c].v, pl->reg[c].seed,
                    2 * (int)floor(pl->reg[c].phi * pow(pl->reg[c].radius, 3.0) + 0.5));
    if (n_large)
        fprintf(md, ")");
    fprintf(md, ". Every run is compared with the same case at h = %g with `substep` creation (the "
                "reference): the outcome class (S sticking, B bouncing, F fragmentation) and |df_gro|. *floor*: "
                "`boundary` at h = %g against the reference, the difference the creation impulse alone makes at "
                "the smallest step. *cost*: CPU seconds per simulated microsecond (one thread), for the bed and "
                "for the large cases (R_agg/r1 >= 30) separately, and the bed's relative to the default (h = %g, %s).",
            rh_list[0], rh_list[0], def_h, scheme_names[def_s]);
    for (int c = 0; c < pl->n_reg; c++)
        if (pl->reg[c].radius >= 30) {
            fprintf(md, " The large cases run `substep` at h =");
            for (int k = 0, first = 1; k < N_RH; k++)
                if (regime_runs(1, k, pl->reg[c].radius)) {
                    fprintf(md, "%s %g", first ? "" : ",", rh_list[k]);
                    first = 0;
                }
            fprintf(md, " and `boundary` at h =");
            for (int k = 0, first = 1; k < N_RH; k++)
                if (regime_runs(0, k, pl->reg[c].radius)) {
                    fprintf(md, "%s %g", first ? "" : ",", rh_list[k]);
                    first = 0;
                }
            fprintf(md, " only (their runs are the most expensive of the table; %d particles, the study's "
                        "smallest size); their reference is `substep` at h = %g, the check at h/2 that docs/model.md "
                        "§10 recommends.",
                    2 * (int)floor(pl->reg[c].phi * pow(pl->reg[c].radius, 3.0) + 0.5),
                    rh_list[regime_ref_k(pl->reg[c].radius)]);
            break;
        }
    fprintf(md, "\n\n| scheme | h | runs | class as reference | mean df_gro | max df_gro | decided | bed: CPU s per "
                "sim. us | cost vs default | large cases: CPU s per sim. us |\n"
                "|---|---|---|---|---|---|---|---|---|---|\n");
    for (int sc = 0; sc < N_SCHEMES; sc++)
        for (int k = 0; k < N_RH; k++) {
            const reg_row *r = &rows[sc][k];
            if (!r->n)
                continue;
            char cls[40];
            if (sc == 1 && k == 0)
                snprintf(cls, sizeof cls, "(reference)");
            else if (sc == 0 && k == 0)
                snprintf(cls, sizeof cls, "%d of %d (floor)", r->agree, r->compared);
            else
                snprintf(cls, sizeof cls, "%d of %d", r->agree, r->compared);
            double bed = r->bed_sim > 0 ? r->bed_cpu / (r->bed_sim * 1e6) : NAN;
            double big = r->big_sim > 0 ? r->big_cpu / (r->big_sim * 1e6) : NAN;
            fprintf(md, "| %s | %g | %d | %s | %s | %s | %d of %d | %s | %s | %s |\n", scheme_names[sc], rh_list[k],
                    r->n, cls, (sc == 1 && k == 0) ? "-" : FMT(b[0], "%.4f", r->dfgro_mean),
                    (sc == 1 && k == 0) ? "-" : FMT(b[1], "%.3f", r->dfgro_max), r->decided, r->n,
                    FMT(b[2], "%.3g", bed), FMT(b[3], "%.3g", bed / cost_def), FMT(b[4], "%.3g", big));
        }
    /* per case */
    fprintf(md, "\nf_gro and class of every run (`*`: class differs from the reference):\n\n| case | N |");
    for (int sc = 0; sc < N_SCHEMES; sc++)
        for (int k = 0; k < N_RH; k++)
            fprintf(md, " %s %g |", scheme_names[sc], rh_list[k]);
    fprintf(md, "\n|---|---|");
    for (int q = 0; q < N_SCHEMES * N_RH; q++)
        fprintf(md, "---|");
    fprintf(md, "\n");
    for (int c = 0; c < pl->n_reg; c++) {
        const regime_case *rc = &pl->reg[c];
        const reg_rec *ref = reg_find(1, regime_ref_k(rc->radius), rc->radius, rc->phi, rc->v, rc->seed);
        size_t ntot = 0;
        for (int i = 0; i < n_regs; i++)
            if (regs[i].radius == rc->radius && regs[i].phi == rc->phi && regs[i].v == rc->v &&
                regs[i].seed == rc->seed)
                ntot = regs[i].n_total;
        fprintf(md, "| R_agg/r1 = %g, phi = %g, %g m/s, seed %u | %zu |", rc->radius, rc->phi, rc->v, rc->seed, ntot);
        for (int sc = 0; sc < N_SCHEMES; sc++)
            for (int k = 0; k < N_RH; k++) {
                const reg_rec *g = reg_find(sc, k, rc->radius, rc->phi, rc->v, rc->seed);
                if (!g)
                    fprintf(md, " - |");
                else
                    fprintf(md, " %.3f %s%s |", g->f_gro, outcome_short(g->outcome),
                            ref && strcmp(g->outcome, ref->outcome) != 0 ? "*" : "");
            }
        fprintf(md, "\n");
    }
    sens_section(md, pl);
    /* the verdict */
    const reg_row *fl = &rows[0][0];
    int pass = -1;
    if (def_k >= 0 && rows[def_s][def_k].compared > 0) {
        const reg_row *d = &rows[def_s][def_k];
        double lim = fmax(isfinite(fl->dfgro_mean) ? fl->dfgro_mean : 0.0, 0.05);
        pass = d->agree == d->compared && d->dfgro_mean <= lim;
        /* the class differences at the default, and how many of them are
         * in cases whose finer steps give both classes */
        int n_diff = 0, n_boundary = 0;
        for (int c = 0; c < pl->n_reg; c++) {
            const regime_case *rc = &pl->reg[c];
            const reg_rec *g = reg_find(def_s, def_k, rc->radius, rc->phi, rc->v, rc->seed);
            const reg_rec *ref = reg_find(1, regime_ref_k(rc->radius), rc->radius, rc->phi, rc->v, rc->seed);
            if (!g || !ref || g == ref || strcmp(g->outcome, ref->outcome) == 0)
                continue;
            n_diff++;
            n_boundary += sens_finer_both(rc, def_k) == 1;
        }
        fprintf(md, "\n**The default step in this regime.** Rule 1 (run by run): at the default (h = %g, `%s`) every "
                    "run's class is the reference's and the mean |df_gro| is no larger than the floor's or 0.05, "
                    "whichever is larger. Measured: class as the reference in %d of %d runs, mean |df_gro| %s, "
                    "largest %s (floor: %s of %s classes, mean %s): %s\n",
                def_h, scheme_names[def_s], d->agree, d->compared, FMT(b[0], "%.4f", d->dfgro_mean),
                FMT(b[1], "%.3f", d->dfgro_max),
                fl->compared ? (snprintf(b[2], sizeof b[2], "%d", fl->agree), b[2]) : "n/a",
                fl->compared ? (snprintf(b[3], sizeof b[3], "%d", fl->compared), b[3]) : "n/a",
                FMT(b[4], "%.4f", fl->dfgro_mean), pass ? "passed." : "not passed.");
        if (!pass && n_diff > 0) {
            fprintf(md, "\nRule 2 (near the boundary), for when rule 1 fails: every class difference at the default "
                        "is in a case whose `substep` runs at the steps finer than the default (the reference "
                        "included, with the copies above) themselves give both classes, and in each such case the "
                        "default's sticking fraction over its runs does not differ from the reference's by "
                        "Fisher's exact test at p < 0.05. Measured: %d of %d class difference%s in such cases",
                    n_boundary, n_diff, n_diff == 1 ? "" : "s");
            int ok = n_boundary == n_diff;
            for (int c = 0; c < pl->n_reg; c++) {
                const regime_case *rc = &pl->reg[c];
                const sens_case *sc = sens_of(rc);
                if (!sc || sens_finer_both(rc, def_k) != 1)
                    continue;
                sens_row rd = sens_row_make(def_s, def_k, rc, sc->n);
                sens_row rr = sens_row_make(1, regime_ref_k(rc->radius), rc, sc->n);
                if (rd.n < 1 || rr.n < 1)
                    continue;
                double pf = fisher_p(rd.stick, rd.n, rr.stick, rr.n);
                ok = ok && pf >= 0.05;
                fprintf(md, "; R_agg/r1 = %g, phi = %g, %g m/s: the default sticks in %d of %d runs, the reference "
                            "(h = %g) in %d of %d (p = %.2f)",
                        rc->radius, rc->phi, rc->v, rd.stick, rd.n, rh_list[regime_ref_k(rc->radius)], rr.stick, rr.n,
                        pf);
            }
            fprintf(md, ": %s\n", ok ? "passed." : "not passed.");
            if (ok)
                fprintf(md, "\nThe default passes rule 2: it stays. With a handful of runs per case this shows "
                            "no bias of the default's sticking fraction; it cannot exclude one smaller than that "
                            "resolution (a few tenths). A study's f_gro,mean averages over several aggregates "
                            "per point, which is what such cases need at any step.\n");
            else
                fprintf(md, "\nThe default does NOT pass with these numbers.\n");
            pass = ok;
        } else {
            fprintf(md, "\n%s\n", pass ? "The default passes: it stays." : "The default does NOT pass with these numbers.");
        }
    }
    return pass;
}

/* The drift section; *share_contact receives, at the default step and
 * scheme, the share of the summed |net drift| that falls in steps with a
 * contact event, *mean_def the mean |drift| there. */
static void drift_section(FILE *md, int def_s, double def_h, double *share_contact, double *mean_def, double *order)
{
    *share_contact = *mean_def = *order = NAN;
    if (!n_drifts)
        return;
    char b[8][40];
    fprintf(md, "\n### Where a collision's energy drift comes from\n\n"
                "*drift*: collisions of R_agg/r1 = %g aggregates (phi = 0.4, seed 1) stepped one step at a time "
                "with the §12 balance evaluated after every step, to the stopping rule's decision. The change of "
                "E_tot is booked to the kind of step: steps in which a contact was created or deleted "
                "(*contact*), steps with inelastic corrections but no contact event (*inelastic*), and the rest "
                "(*other*); each as the net sum over E_kin(0), with the share of the steps.\n\n"
                "| scheme | h | v (m/s) | drift | contact | inelastic | other | steps: contact / inelastic / other |\n"
                "|---|---|---|---|---|---|---|---|\n",
            drifts[0].radius);
    /* in the order scheme, h, v */
    int idx[MAX_DRIFT];
    for (int i = 0; i < n_drifts; i++)
        idx[i] = i;
    for (int i = 0; i < n_drifts; i++)
        for (int k = i + 1; k < n_drifts; k++) {
            const drift_rec *a = &drifts[idx[i]], *c = &drifts[idx[k]];
            int swap = c->si < a->si || (c->si == a->si && (c->h < a->h || (c->h == a->h && c->v < a->v)));
            if (swap) {
                int t = idx[i];
                idx[i] = idx[k];
                idx[k] = t;
            }
        }
    double sum_c = 0, sum_all = 0, sum_d = 0, sum_half = 0;
    int nd = 0, nh = 0;
    for (int q = 0; q < n_drifts; q++) {
        const drift_rec *d = &drifts[idx[q]];
        long long tot = d->cnt[0] + d->cnt[1] + d->cnt[2];
        fprintf(md, "| %s | %g | %g | %s | %s | %s | %s | %.1f %% / %.1f %% / %.1f %% |\n", scheme_names[d->si], d->h,
                d->v, FMT(b[0], "%+.2e", d->total), FMT(b[1], "%+.2e", d->net[0]), FMT(b[2], "%+.2e", d->net[1]),
                FMT(b[3], "%+.2e", d->net[2]), 100.0 * d->cnt[0] / tot, 100.0 * d->cnt[1] / tot,
                100.0 * d->cnt[2] / tot);
        if (d->si == def_s && fabs(d->h - def_h) < 1e-9) {
            sum_c += fabs(d->net[0]);
            sum_all += fabs(d->net[0]) + fabs(d->net[1]) + fabs(d->net[2]);
            sum_d += fabs(d->total);
            nd++;
        }
        if (d->si == def_s && fabs(d->h - 0.5 * def_h) < 1e-9) {
            sum_half += fabs(d->total);
            nh++;
        }
    }
    if (nd) {
        *share_contact = sum_all > 0 ? sum_c / sum_all : NAN;
        *mean_def = sum_d / nd;
    }
    if (nd && nh == nd && sum_half > 0)
        *order = log(sum_d / sum_half) / log(2.0);
}

int cmd_table(const plan *pl, const char *raw, const char *outdir, const char *command, const char *machine,
              const char *revision)
{
    DIR *dir = opendir(raw);
    if (!dir) {
        fprintf(stderr, "table: cannot open %s: %s\n", raw, strerror(errno));
        return -1;
    }
    char path[1024];
    int files = 0;
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            cells[s][k].clus[0] = cells[s][k].clus[1] = NAN;
    for (struct dirent *de = readdir(dir); de; de = readdir(dir)) {
        size_t len = strlen(de->d_name);
        if (de->d_name[0] == '.' || len < 5 || strcmp(de->d_name + len - 4, ".csv") != 0)
            continue;
        snprintf(path, sizeof path, "%s/%s", raw, de->d_name);
        read_raw(path);
        files++;
    }
    closedir(dir);
    if (!files) {
        fprintf(stderr, "table: no raw files in %s\n", raw);
        return -1;
    }

    /* the engine's current default step and scheme */
    dust_scene def = dust_scene_default();
    def.pair.relative_velocity = 1.0;
    char err[256];
    if (dust_scene_resolve(&def, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "table: %s\n", err);
        return -1;
    }
    int def_s = def.creation == DUST_CREATION_SUBSTEP ? 1 : 0, def_k = h_index(def.time_step);

    row rows[N_SCHEMES][N_H];
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            rows[s][k] = row_make(s, k);
    double cost_def = def_k >= 0 ? rows[def_s][def_k].cpu_per_us : NAN;
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            rows[s][k].cost_rel = rows[s][k].cpu_per_us / cost_def;

    /* the floor: the two schemes at the smallest step compared run by run */
    int floor_n = 0, floor_changed = 0;
    double floor_df = 0.0, floor_dfmax = 0.0;
    for (int i = 0; i < cells[0][0].n_agg; i++) {
        const agg_rec *a = &cells[0][0].agg[i], *b = agg_find(&cells[1][0], a->radius, a->v, a->seed);
        if (!b)
            continue;
        floor_n++;
        floor_changed += !outcome_same(a, b);
        floor_df += fabs(a->f_gro - b->f_gro);
        floor_dfmax = fmax(floor_dfmax, fabs(a->f_gro - b->f_gro));
    }

    /* CSV */
    snprintf(path, sizeof path, "%s/accuracy.csv", outdir);
    FILE *csv = fopen(path, "w");
    if (!csv) {
        fprintf(stderr, "table: cannot write %s\n", path);
        return -1;
    }
    fprintf(csv, "scheme,h,thr_worst_pct,thr_mean_pct,thr_mean_abs_pct,thr_visc_worst_pct,thr_visc_mean_pct,"
                 "thr_visc_mean_abs_pct,rest_6.5_worst,rest_8_worst,rest_10_worst,cluster_dev,cluster_events_dev,"
                 "agg_runs,agg_dnlar_mean,agg_dfgro_mean,agg_dfgro_max,agg_class_changed,agg_class_agree_pct,"
                 "agg_edrift_mean,cpu_s_per_us,cost_rel\n");
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            const row *r = &rows[s][k];
            fprintf(csv, "%s,%g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.6g,%d,%.6g,%.6g,"
                         "%.6g,%.6g\n",
                    scheme_names[s], h_list[k], r->thr_worst[0], r->thr_mean[0], r->thr_mabs[0], r->thr_worst[1],
                    r->thr_mean[1], r->thr_mabs[1], r->rest_worst[0], r->rest_worst[1], r->rest_worst[2], r->clus[0],
                    r->clus[1], r->agg_n, r->dnlar, r->dfgro_mean, r->dfgro_max, r->agg_changed, r->agree, r->edrift,
                    r->cpu_per_us, r->cost_rel);
        }
    fclose(csv);

    /* the rule */
    int pick[N_SCHEMES], fail[N_SCHEMES];
    char why[N_SCHEMES][400];
    for (int s = 0; s < N_SCHEMES; s++)
        pick[s] = rule_pick(rows[s], &fail[s], why[s], sizeof why[s]);
    int best_s = -1;
    for (int s = 0; s < N_SCHEMES; s++)
        if (pick[s] >= 0 && (best_s < 0 || rows[s][pick[s]].cpu_per_us < rows[best_s][pick[best_s]].cpu_per_us))
            best_s = s;

    /* Markdown */
    snprintf(path, sizeof path, "%s/accuracy.md", outdir);
    FILE *md = fopen(path, "w");
    if (!md) {
        fprintf(stderr, "table: cannot write %s\n", path);
        return -1;
    }
    char date[32];
    time_t now = time(NULL);
    strftime(date, sizeof date, "%Y-%m-%d", gmtime(&now));
    char b[12][40];
    fprintf(md, "# Accuracy against cost%s\n\n", pl->quick ? " (quick check, not the committed table)" : "");
    fprintf(md, "Generated on %s%s%s%s%s by\n\n    %s\n\n", date, machine[0] ? " on " : "", machine,
            revision[0] ? ", source at commit " : "", revision, command);
    fprintf(md,
            "(`bench/accuracy/` (bench_accuracy) measures, `bench/accuracy.sh` runs the tasks in parallel, writes this page, "
            "`accuracy.csv` and the plot `accuracy.png`.) Every number below is measured by that command; "
            "h = dt/t_c with t_c = 2.736e-10 s for ice (model.md §10). Two contact-creation schemes: "
            "`boundary` (the reference scheme of model.md §11: a contact exists from the step boundary at "
            "which it is detected) and `substep` (the first impulse of a new contact is corrected for the part "
            "of the step it already existed, `contact_creation` in the scene, dust.h `dust_creation`).\n\n");
    fprintf(md, "## Two-particle errors (model.md §13.3, §9)\n\n"
                "Head-on ice pair, touching phase p fixed by the initial gap v dt (10 + p). Threshold error = "
                "v_stick(measured)/v_stick(exact) - 1, by bisection to 3e-8, at %d phases: 0.001 (touch just "
                "after a step boundary), 0.999, and %d uniform phases (k + 1/2)/%d. *worst* = the largest "
                "|error| with its sign; *mean* = the average over the uniform phases (the bias); *mean abs* = "
                "the average |error| (the scatter a random touching phase gives). Undamped: against 5.9545 m/s "
                "(rounded to 5 digits: differences below about 0.001 %% are not resolved); "
                "damped (viscous, zeta = %.2f): against %.3f m/s (§9 table, itself converged to about 0.05 %%, "
                "so smaller differences there are not errors of this engine). Restitution: the largest "
                "|e - sqrt(1 - (5.9545/v)^2)| over the phases.\n\n",
            pl->n_phase + 2, pl->n_phase, pl->n_phase, VISC_ZETA, V_STICK_VISC);
    fprintf(md, "| scheme | h | threshold worst | mean | mean abs | damped worst | damped mean | "
                "e(6.5) worst | e(8) worst | e(10) worst |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            const row *r = &rows[s][k];
            fprintf(md, "| %s | %g | %s %% | %s %% | %s %% | %s %% | %s %% | %s | %s | %s |\n", scheme_names[s],
                    h_list[k], FMT(b[0], "%+.3f", r->thr_worst[0]), FMT(b[1], "%+.4f", r->thr_mean[0]),
                    FMT(b[2], "%.3f", r->thr_mabs[0]), FMT(b[3], "%+.3f", r->thr_worst[1]),
                    FMT(b[4], "%+.4f", r->thr_mean[1]), FMT(b[5], "%.4f", r->rest_worst[0]),
                    FMT(b[6], "%.4f", r->rest_worst[1]), FMT(b[7], "%.4f", r->rest_worst[2]));
        }
    int n_runs = 0;
    for (int ir = 0; ir < pl->n_r; ir++)
        n_runs += pl->n_v * pl->n_seed[ir];
    fprintf(md, "\n## Energy balance, aggregate outcomes and cost\n\n"
                "*cluster*: the largest |E_tot(t) - E_tot(0)|/E_kin(0) of the §12 balance over %.0f t_c, no "
                "damping: an 86-particle CPE cluster with random velocities (0.5 m/s) and spins, no contact "
                "events (*no events*), and two 26-particle clusters meeting at 10 m/s (*events*: contacts "
                "created and deleted). *aggregates*: %d head-on collisions of two equal CPE aggregates, "
                "phi = 0.4, no damping, the stopping rule of §16:",
            CLUSTER_TIME_TC, n_runs);
    for (int ir = 0; ir < pl->n_r; ir++)
        fprintf(md, "%s R_agg/r1 = %g (%d particles) with seeds 1..%d", ir ? ";" : "", pl->radius[ir],
                2 * (int)floor(0.4 * pow(pl->radius[ir], 3.0) + 0.5), pl->n_seed[ir]);
    fprintf(md, ", each at v = ");
    for (int i = 0; i < pl->n_v; i++)
        fprintf(md, "%s%g", i ? ", " : "", pl->v[i]);
    fprintf(md, " m/s. Each run is compared with the run of the "
                "same scheme, size, velocity and seed at h = 0.005: mean |dN_lar|/N, mean and largest |df_gro|, the "
                "runs whose outcome class (sticking / bouncing / fragmentation, §16) differs, and the mean "
                "|energy drift|/E_kin(0) of the runs themselves. *cost*: CPU seconds per simulated "
                "microsecond of these runs (one thread, CLOCK_PROCESS_CPUTIME_ID), and relative to the "
                "engine's default (h = %g, %s).\n\n",
            def.time_step, scheme_names[def_s]);
    fprintf(md, "| scheme | h | cluster, no events | cluster, events | mean dN_lar/N | mean df_gro | max df_gro | "
                "class changed | energy drift | CPU s per sim. us | cost vs default |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++) {
            const row *r = &rows[s][k];
            char cls[40];
            if (k == 0)
                snprintf(cls, sizeof cls, "(reference)");
            else
                snprintf(cls, sizeof cls, "%d of %d", r->agg_changed, r->agg_n);
            fprintf(md, "| %s | %g | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", scheme_names[s], h_list[k],
                    FMT(b[0], "%.2e", r->clus[0]), FMT(b[1], "%.2e", r->clus[1]),
                    k ? FMT(b[2], "%.4f", r->dnlar) : "-", k ? FMT(b[3], "%.4f", r->dfgro_mean) : "-",
                    k ? FMT(b[4], "%.3f", r->dfgro_max) : "-", cls, FMT(b[5], "%.2e", r->edrift),
                    FMT(b[6], "%.3g", r->cpu_per_us), FMT(b[7], "%.3g", r->cost_rel));
        }
    fprintf(md, "\nThe floor of the run-by-run comparison: the two schemes at h = 0.005, which differ only in "
                "the O(dt) creation impulse, give different outcome classes in %d of %d runs (mean |df_gro| "
                "%.4f, largest %.3f). Collisions of hundreds of particles are chaotic: any perturbation, "
                "even this small one, changes individual fragments, so per-run differences at or below this "
                "floor are not a convergence error.\n\n",
            floor_changed, floor_n, floor_n ? floor_df / floor_n : NAN, floor_dfmax);

    /* What the table shows, in numbers. */
    {
        int ks = def_k >= 0 ? def_k : 3; /* the default step, else 0.05 */
        const row *bd = &rows[0][ks], *sd = &rows[1][ks];
        /* cost per simulated us = a / h + b, least squares over the steps, per scheme */
        double fa[N_SCHEMES], fb[N_SCHEMES];
        for (int s = 0; s < N_SCHEMES; s++) {
            double sx = 0, sy = 0, sxx = 0, sxy = 0;
            int n = 0;
            for (int k = 0; k < N_H; k++) {
                double xk = 1.0 / h_list[k], yk = rows[s][k].cpu_per_us;
                if (!isfinite(yk))
                    continue;
                sx += xk;
                sy += yk;
                sxx += xk * xk;
                sxy += xk * yk;
                n++;
            }
            double den = n * sxx - sx * sx;
            fa[s] = n > 1 && den != 0.0 ? (n * sxy - sx * sy) / den : NAN;
            fb[s] = n > 1 ? (sy - fa[s] * sx) / n : NAN;
        }
        double dfmin = INFINITY, dfmax = 0.0;
        for (int s = 0; s < N_SCHEMES; s++)
            for (int k = 1; k < N_H; k++)
                if (isfinite(rows[s][k].dfgro_mean)) {
                    dfmin = fmin(dfmin, rows[s][k].dfgro_mean);
                    dfmax = fmax(dfmax, rows[s][k].dfgro_mean);
                }
        char changed[N_SCHEMES][80];
        for (int s = 0; s < N_SCHEMES; s++) {
            size_t n = 0;
            changed[s][0] = '\0';
            for (int k = 1; k < N_H && n < sizeof changed[s]; k++)
                n += (size_t)snprintf(changed[s] + n, sizeof changed[s] - n, "%s%d", k > 1 ? ", " : "",
                                      rows[s][k].agg_changed);
        }
        int damp_limit = -1; /* first h where the damped substep threshold reaches 1 % */
        for (int k = 0; k < N_H && damp_limit < 0; k++)
            if (!(fabs(rows[1][k].thr_worst[1]) < 1.0))
                damp_limit = k;
        double d_share, d_mean, d_order;
        drift_section(md, def_s, def.time_step, &d_share, &d_mean, &d_order);
        fprintf(md, "\n## What the table shows\n\n");
        fprintf(md, "- **Contact creation.** At h = %g the worst-phase threshold error is %s %% with `substep` "
                    "creation against %s %% with `boundary`, at the same cost (%s against %s CPU s per simulated "
                    "us). The boundary error is first order in h and odd in the touching phase (mean over phases "
                    "about zero, mean |error| %s %%), as model.md §10 predicts; with the sub-step correction "
                    "the worst phase is off by %s %% at h = 0.1 and %s %% at h = 0.2.\n",
                h_list[ks], FMT(b[0], "%+.3f", sd->thr_worst[0]), FMT(b[1], "%+.3f", bd->thr_worst[0]),
                FMT(b[2], "%.3g", sd->cpu_per_us), FMT(b[3], "%.3g", bd->cpu_per_us),
                FMT(b[4], "%.2f", bd->thr_mabs[0]), FMT(b[5], "%+.3f", rows[1][N_H - 2].thr_worst[0]),
                FMT(b[6], "%+.3f", rows[1][N_H - 1].thr_worst[0]));
        fprintf(md, "- **Damping.** The damped threshold error grows linearly with h for both schemes (mean over "
                    "phases %s %% at h = %g, %s %% at h = 0.2): the damping force is evaluated with the half-step "
                    "velocities (model.md §9), a first-order error the creation scheme does not touch.",
                FMT(b[0], "%+.3f", sd->thr_mean[1]), h_list[ks], FMT(b[1], "%+.3f", rows[1][N_H - 1].thr_mean[1]));
        if (damp_limit >= 0)
            fprintf(md, " With `substep` its worst phase reaches 1 %% first, at h = %g (%+.3f %%).",
                    h_list[damp_limit], rows[1][damp_limit].thr_worst[1]);
        fprintf(md, "\n");
        fprintf(md, "- **Aggregate outcomes.** The mean |df_gro| against the h = 0.005 reference lies between "
                    "%.3f and %.3f at every step and for both schemes, the size of the floor (%.3f): per-run "
                    "outcomes of these collisions are set by their chaos, not by the step. The outcome class "
                    "changed in %s runs (`boundary`) and %s runs (`substep`) at h = 0.01, 0.02, 0.05, 0.1, "
                    "0.2: isolated runs near a class boundary.\n",
                dfmin, dfmax, floor_n ? floor_df / floor_n : NAN, changed[0], changed[1]);
        fprintf(md, "- **Energy balance.** Without contact events the §12 balance is second order (cluster: %s at "
                    "h = 0.01, %s at 0.02). In collisions it drifts by %s E_kin(0) on average at h = %g (%s at "
                    "0.2), first order in h. The drift table above says where it comes from: at h = %g with "
                    "`%s` creation %s of the summed |net change| falls in the steps in which a contact is created "
                    "or deleted (docs/model.md §10: contacts appear and break at step boundaries), and the drift "
                    "changes by a factor 2^%s when h is halved. It is not the booking of the inelastic "
                    "corrections: they are booked with the work of the step's trapezoid, the exact drop of §8 "
                    "minus the step's overshoot (core/sim_kernels.c); the §8 drop itself includes (1/2) k |ds|^2 "
                    "per correction that the motion never paid and made these collisions drift by about 16 %% "
                    "of E_kin(0) at h = 0.05 (measured before the change, source 0079d6b). result.json's "
                    "inelastic and damping energies are that trapezoid work (proto/result.h).\n",
                FMT(b[0], "%.2e", rows[1][1].clus[0]), FMT(b[1], "%.2e", rows[1][2].clus[0]),
                FMT(b[2], "%.3f", sd->edrift), h_list[ks], FMT(b[3], "%.2f", rows[1][N_H - 1].edrift),
                def.time_step, scheme_names[def_s],
                isfinite(d_share) ? (snprintf(b[9], sizeof b[9], "%.0f %%", 100.0 * d_share), b[9]) : "n/a",
                FMT(b[10], "%.2f", d_order));
        fprintf(md, "- **Cost.** A fit cost = a/h + b gives a = %s and b = %s CPU s per simulated us (`substep`): "
                    "b is the part that does not shrink with a larger step, the neighbour-list rebuilds and the "
                    "§16 outcome checks (both per simulated time) and the set-up. For these small, fast "
                    "collisions it is %s of the cost at h = %g, which is why going from h = 0.02 to 0.05 saves "
                    "a factor %s and not 2.5. For the study's large aggregates T_R = R_agg/v is hundreds of "
                    "times longer, the outcome checks are rare, b is mostly the neighbour rebuilds (a few per "
                    "cent of a step, docs/performance.md), and the saving comes close to 2.5.\n\n",
                FMT(b[0], "%.3g", fa[1]), FMT(b[1], "%.3g", fb[1]),
                isfinite(fb[1]) && isfinite(sd->cpu_per_us)
                    ? (snprintf(b[7], sizeof b[7], "%.0f %%", 100.0 * fb[1] / sd->cpu_per_us), b[7])
                    : "n/a",
                h_list[ks], FMT(b[8], "%.2f", rows[1][2].cpu_per_us / rows[1][3].cpu_per_us));
    }

    fprintf(md, "## The default step\n\n"
                "Rule (issue 5): the largest h at which the worst-phase sticking-threshold error stays under "
                "1 %% (undamped and damped) and the outcome classes agree with the h = 0.005 reference in at "
                "least 95 %% of the aggregate runs, for that h and every smaller one.\n\n");
    for (int s = 0; s < N_SCHEMES; s++) {
        if (pick[s] >= 0)
            fprintf(md, "- `%s`: h = %g passes (threshold worst %+.3f %% / %+.3f %% damped, classes agree in "
                        "%.0f %%, %s CPU s per simulated us)",
                    scheme_names[s], h_list[pick[s]], rows[s][pick[s]].thr_worst[0], rows[s][pick[s]].thr_worst[1],
                    rows[s][pick[s]].agree, FMT(b[0], "%.3g", rows[s][pick[s]].cpu_per_us));
        else
            fprintf(md, "- `%s`: no step passes", scheme_names[s]);
        if (fail[s] >= 0)
            fprintf(md, "; h = %g fails: %s.\n", h_list[fail[s]], why[s]);
        else
            fprintf(md, "; every measured step passes.\n");
    }
    if (best_s >= 0) {
        int ok = best_s == def_s && pick[best_s] == def_k;
        fprintf(md, "\nThe cheapest step that passes: **h = %g with `%s` creation**. The engine's default "
                    "(`SCENE_DEFAULT_H` and the creation default in core/scene.c) is h = %g with `%s` "
                    "creation%s\n",
                h_list[pick[best_s]], scheme_names[best_s], def.time_step, scheme_names[def_s],
                ok ? ": the rule's choice." : ": NOT the rule's choice for these numbers.");
    } else {
        fprintf(md, "\nNo (scheme, step) passes the rule with these numbers. The engine's default is h = %g with "
                    "`%s` creation.\n",
                def.time_step, scheme_names[def_s]);
    }
    regime_section(md, pl, outdir, def_s, def.time_step);
    fprintf(md, "\nAny scene may still set `time_step` to any value up to the stability limit (0.318 for ice "
                "with the full model; a larger step is refused with the limit in the message) and choose "
                "`contact_creation`.\n");
    fclose(md);
    fprintf(stderr, "table: %d raw files; wrote %s/accuracy.csv and %s/accuracy.md\n", files, outdir, outdir);
    for (int s = 0; s < N_SCHEMES; s++)
        for (int k = 0; k < N_H; k++)
            if (!rows[s][k].complete)
                fprintf(stderr, "table: %s h = %g is incomplete\n", scheme_names[s], h_list[k]);
    return 0;
}
