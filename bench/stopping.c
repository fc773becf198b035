/*
 * stopping.c -- the "outcome decided" stopping rule against the full-length
 * run, on head-on collisions that bounce, stick or sit near the boundary
 * (issue 12).  bench/stopping.sh drives it and docs/stopping.md shows the
 * result.
 *
 *   bench_stopping list [--quick]
 *       the cases, one per line (R PHI V SEED), most expensive first
 *   bench_stopping task --raw DIR R PHI V SEED
 *       runs one case to max_time = t_touch + 10 T_R and writes its row to
 *       DIR/<R>_<PHI>_<V>_<SEED>.csv and its per-check trace to
 *       DIR/trace/<same>.csv (temporary name, then renamed: a file that
 *       exists is complete, and an interrupted set can be resumed)
 *   bench_stopping table --raw DIR --out DIR [--command TEXT] [--machine TEXT] [--revision TEXT] [KEEP.csv]
 *       docs/stopping.md and docs/stopping.csv from every row of DIR, and
 *       from the rows of KEEP.csv (an earlier stopping.csv) whose case is
 *       not in DIR; DIR's rows are at --revision, KEEP's at their own
 *       revision column.  OUT/stopping_runs.csv, when there, adds the
 *       collisions run by `dustdemd run` (stopping.sh --add-run)
 *
 * One run gives both answers.  The job runs with when_decided false and
 * records its first decided check (dust_result.decision): the rule only
 * reads the state, so that record is bit for bit what a run stopping there
 * gives (tests/regress/test_early_stop.c proves it, state hash included),
 * and the end of the same run is the full-length answer.
 *
 * Each row holds, besides the two answers, what §16 as docs/model.md writes it
 * would have decided on the same trajectory (evaluated here from the
 * per-check record: t >= t_touch + 2 T_R, no contact created or deleted for
 * 0.5 T_R, one fragment or the two largest receding with a surface gap of
 * at least 0.5 r1), the last check at which N_lar changed (when the
 * outcome really settled), and the last event of each kind of the
 * stronger rule (contact, stretch, dissipation; dust.h dust_stop) before
 * its decision, computed here with the job's definitions from the same
 * record, to show which test held the decision back.  CPU time is that of
 * the process (CLOCK_PROCESS_CPUTIME_ID), one thread; the CPU time at the
 * decision is read off the trace.
 *
 * Default scene otherwise: ice, full Wada model, no damping, h = 0.05 with
 * sub-step creation, CPE aggregates of equal size and filling factor,
 * gap 0.5 r1, the seed's own pair of aggregates.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "bench_util.h"
#include "dust.h"

/* ------------------------------------------------------------ the plan */

typedef struct bcase {
    double radius, phi, v;
    unsigned seed;
} bcase;

/* Bouncing, sticking and boundary cases: filling factors 0.5-0.65 (denser
 * aggregates bounce), R_agg/r1 = 12-20, 1-10 m/s, several seeds; then
 * phi = 0.4, the study's filling factor, at R_agg/r1 = 20-25 (issue 19). */
static const bcase full_plan[] = {
    {12, 0.50, 3, 1},  {12, 0.55, 3, 1},  {12, 0.60, 3, 1},  {12, 0.65, 3, 1},  {12, 0.50, 5, 1},
    {12, 0.55, 5, 1},  {12, 0.60, 5, 1},  {12, 0.65, 5, 1},  {12, 0.60, 1, 2},  {12, 0.65, 10, 2},
    {12, 0.60, 10, 1}, {14, 0.65, 3, 1},  {14, 0.65, 3, 2},  {14, 0.55, 3, 2},  {14, 0.60, 3, 1},
    {14, 0.60, 3, 2},  {14, 0.60, 10, 1}, {14, 0.50, 5, 1},  {16, 0.60, 5, 1},  {16, 0.60, 5, 2},
    {16, 0.65, 10, 1}, {20, 0.60, 10, 1},
    {20, 0.40, 10, 1}, {20, 0.40, 5, 1},  {20, 0.40, 3, 1},  {20, 0.40, 1, 1},  {25, 0.40, 10, 1},
    {25, 0.40, 5, 1},
};
static const bcase quick_plan[] = {{8, 0.65, 10, 1}, {8, 0.55, 10, 1}};

static const bcase *plan_cases(int quick, int *n)
{
    *n = quick ? (int)(sizeof quick_plan / sizeof quick_plan[0]) : (int)(sizeof full_plan / sizeof full_plan[0]);
    return quick ? quick_plan : full_plan;
}

static void case_name(const bcase *c, char *buf, size_t cap)
{
    snprintf(buf, cap, "%g_%g_%g_%u", c->radius, c->phi, c->v, c->seed);
}

/* ----------------------------------------------------- one check's record */

typedef struct check_rec {
    int64_t step;
    double t;           /* s */
    int64_t events;     /* created + deleted, cumulative */
    size_t n_frag, n1, n2;
    double d_origin;    /* m; NaN when C1 holds one origin */
    double inel;        /* J, inelastic work so far */
    int c12_receding;   /* C1, C2 receding (2+ fragments) */
    double gap12;       /* m, C1-C2 surface gap; +inf when at least the reach, NaN when not computed */
    double cpu;         /* s since the job was created */
} check_rec;

/* Whether fragments 0 and 1 recede: (V1 - V2) . (X1 - X2) > 0. */
static int c12_receding(const dust_sim *s, const dust_fragments *f)
{
    const double *x = dust_sim_positions(s), *v = dust_sim_velocities(s);
    double m[2] = {0, 0}, X[2][3] = {{0}}, V[2][3] = {{0}};
    for (size_t i = 0; i < dust_sim_n(s); i++) {
        int l = f->label[i];
        if (l > 1)
            continue;
        double mi = dust_sim_mass(s, i);
        m[l] += mi;
        for (int d = 0; d < 3; d++) {
            X[l][d] += mi * x[3 * i + d];
            V[l][d] += mi * v[3 * i + d];
        }
    }
    double r = 0;
    for (int d = 0; d < 3; d++)
        r += (V[0][d] / m[0] - V[1][d] / m[1]) * (X[0][d] / m[0] - X[1][d] / m[1]);
    return r > 0;
}

/* Smallest surface gap between fragments 0 and 1, by a sorted sweep along x
 * (pairs farther apart in x than the reach cannot be closer); +inf when no
 * pair is within reach. */
static int cmp_x(const void *a, const void *b)
{
    double xa = ((const double *)a)[0], xb = ((const double *)b)[0];
    return (xa > xb) - (xa < xb);
}

static double gap12(const dust_sim *s, const dust_fragments *f, double reach)
{
    size_t n = dust_sim_n(s), nb = 0;
    const double *x = dust_sim_positions(s);
    double *pb = malloc(4 * n * sizeof *pb);
    if (!pb)
        return NAN;
    double rmax = 0;
    for (size_t i = 0; i < n; i++) {
        rmax = fmax(rmax, dust_sim_radius(s, i));
        if (f->label[i] == 1) {
            memcpy(&pb[4 * nb], &x[3 * i], 3 * sizeof(double));
            pb[4 * nb + 3] = dust_sim_radius(s, i);
            nb++;
        }
    }
    qsort(pb, nb, 4 * sizeof(double), cmp_x);
    double best = INFINITY, w = 2 * rmax + reach;
    for (size_t i = 0; i < n; i++) {
        if (f->label[i] != 0)
            continue;
        double xi = x[3 * i];
        size_t lo = 0, hi = nb;
        while (lo < hi) { /* first with x >= xi - w */
            size_t mid = (lo + hi) / 2;
            if (pb[4 * mid] < xi - w)
                lo = mid + 1;
            else
                hi = mid;
        }
        for (size_t k = lo; k < nb && pb[4 * k] <= xi + w; k++) {
            double e2 = 0;
            for (int d = 0; d < 3; d++)
                e2 += (x[3 * i + d] - pb[4 * k + d]) * (x[3 * i + d] - pb[4 * k + d]);
            best = fmin(best, sqrt(e2) - dust_sim_radius(s, i) - pb[4 * k + 3]);
        }
    }
    free(pb);
    return best < reach ? best : INFINITY;
}

/* ------------------------------------------------------------ one case */

typedef struct case_row {
    bcase c;
    size_t n_total, n_target, n_projectile;
    double t_r, t_touch, t_max; /* s */
    int64_t steps_full;
    double cpu_full;
    size_t nlar_full;
    char class_full[16];
    /* the stronger rule (the job's record) */
    int dec;
    int64_t dec_step;
    double dec_t, dec_cpu;
    size_t dec_nlar;
    char dec_class[16];
    double last_contact, last_stretch, last_dissip; /* s, before the decision; -1 none */
    /* §16 as written */
    int old;
    double old_t, old_cpu;
    size_t old_nlar;
    char old_class[16];
    /* when N_lar last changed */
    double settled_t;
    /* the source the row comes from (the table's --revision, or the kept
     * table's column) */
    char revision[64];
} case_row;

static const char *class_of(size_t nlar, size_t nt, size_t np)
{
    if (nlar < nt)
        return "fragmentation";
    return 2 * (nlar - nt) > np ? "sticking" : "bouncing";
}

static int run_case(const bcase *c, FILE *trace, case_row *row)
{
    memset(row, 0, sizeof *row);
    row->c = *c;
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.aggregate.radius_over_r1 = c->radius;
    sc.collision.aggregate.filling_factor = c->phi;
    sc.collision.relative_velocity = c->v;
    sc.collision.seed = c->seed;
    sc.stop.when_decided = false;
    char err[512];
    double c0 = bench_cpu_seconds();
    dust_job *j = NULL;
    if (dust_job_new(&j, &sc, 1, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "stopping: %s\n", err);
        return -1;
    }
    const dust_scene *rs = dust_job_scene(j);
    const dust_sim *s = dust_job_sim(j);
    const dust_stop *stop = &rs->stop;
    row->t_r = dust_scene_crossing_time(rs);
    row->t_touch = dust_scene_touch_time(rs);
    row->t_max = stop->max_time;
    dust_result r0;
    if (dust_job_result(j, &r0, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "stopping: %s\n", err);
        dust_job_destroy(&j);
        return -1;
    }
    row->n_total = r0.n_total;
    row->n_target = r0.n_target;
    row->n_projectile = r0.n_projectile;
    dust_result_free(&r0);
    const int64_t every = (int64_t)fmax(1.0, floor(stop->check_interval / dust_sim_dt(s) + 0.5));
    size_t cap = 1024, nrec = 0;
    check_rec *rec = malloc(cap * sizeof *rec);
    if (!rec) {
        dust_job_destroy(&j);
        return -1;
    }
    fprintf(trace, "step,t_over_TR,events,fragments,n1,n2,d_origin_over_r1,inelastic_over_ekin0,c12_receding,"
                   "gap12_over_r1,cpu_s\n");
    double ekin0 = NAN, r1 = rs->material.radius;
    {
        dust_energy e;
        dust_sim_energy(s, &e);
        ekin0 = e.kin_trans + e.kin_rot;
    }
    /* §16 as written, on the fly */
    double old_last_event = -INFINITY;
    int64_t ev_start;
    {
        dust_counters cn;
        dust_sim_counters(s, &cn);
        ev_start = cn.created + cn.deleted;
    }
    int64_t old_seen = ev_start;
    bool fin = false;
    int rc = 0;
    while (!fin) {
        if (dust_job_advance(j, every, &fin, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "stopping: %s\n", err);
            rc = -1;
            break;
        }
        if (nrec == cap) {
            cap *= 2;
            check_rec *nr = realloc(rec, cap * sizeof *rec);
            if (!nr) {
                rc = -1;
                break;
            }
            rec = nr;
        }
        check_rec *k = &rec[nrec++];
        memset(k, 0, sizeof *k);
        dust_counters cn;
        dust_sim_counters(s, &cn);
        dust_energy e;
        dust_sim_energy(s, &e);
        dust_fragments f;
        if (dust_sim_fragments(s, &f) != DUST_OK) {
            rc = -1;
            break;
        }
        k->step = dust_sim_steps(s);
        k->t = dust_sim_time(s);
        k->events = cn.created + cn.deleted;
        k->n_frag = f.n_fragments;
        k->n1 = f.n_fragments ? f.sizes[0] : 0;
        k->n2 = f.n_fragments > 1 ? f.sizes[1] : 0;
        k->d_origin = dust_fragment_origin_separation(s, &f, row->n_target);
        k->inel = e.inel_sliding + e.inel_rolling + e.inel_twisting;
        k->c12_receding = f.n_fragments > 1 ? c12_receding(s, &f) : 0;
        k->gap12 = NAN;
        if (k->events != old_seen) {
            old_seen = k->events;
            old_last_event = k->t;
        }
        if (!row->old && k->t >= stop->min_time && k->t - old_last_event >= stop->quiet_window) {
            int ok = f.n_fragments <= 1;
            if (!ok && k->c12_receding) {
                k->gap12 = gap12(s, &f, stop->separation_gap);
                ok = k->gap12 >= stop->separation_gap;
            }
            if (ok) {
                row->old = 1;
                row->old_t = k->t;
                row->old_nlar = k->n1;
            }
        }
        k->cpu = bench_cpu_seconds() - c0;
        if (row->old && row->old_t == k->t)
            row->old_cpu = k->cpu;
        fprintf(trace, "%lld,%.6f,%lld,%zu,%zu,%zu,%.9g,%.9g,%d,%.6g,%.3f\n", (long long)k->step, k->t / row->t_r,
                (long long)k->events, k->n_frag, k->n1, k->n2, k->d_origin / r1, k->inel / ekin0, k->c12_receding,
                k->gap12 / r1, k->cpu);
        dust_fragments_free(&f);
    }
    if (rc == 0) {
        dust_result r;
        if (dust_job_result(j, &r, err, sizeof err) != DUST_OK) {
            fprintf(stderr, "stopping: %s\n", err);
            rc = -1;
        } else {
            row->cpu_full = bench_cpu_seconds() - c0;
            row->steps_full = r.steps;
            row->nlar_full = r.n_largest;
            snprintf(row->class_full, sizeof row->class_full, "%s", dust_outcome_name(r.outcome));
            row->dec = r.decision.reached;
            row->dec_step = r.decision.step;
            row->dec_t = r.decision.time;
            row->dec_nlar = r.decision.n_largest;
            snprintf(row->dec_class, sizeof row->dec_class, "%s",
                     r.decision.reached ? dust_outcome_name(r.decision.outcome) : "-");
            snprintf(row->old_class, sizeof row->old_class, "%s",
                     row->old ? class_of(row->old_nlar, row->n_target, row->n_projectile) : "-");
            dust_result_free(&r);
        }
    }
    if (rc == 0) {
        /* settled: the last check at which N_lar changed */
        row->settled_t = 0;
        for (size_t i = 1; i < nrec; i++)
            if (rec[i].n1 != rec[i - 1].n1)
                row->settled_t = rec[i].t;
        /* the stronger rule's events up to its decision, with the job's
         * definitions (job.c job_check), to say which test held it back */
        row->last_contact = row->last_stretch = row->last_dissip = -1;
        double low = NAN, inel_prev = 0.0;
        for (size_t i = 0; i < nrec; i++) {
            const check_rec *k = &rec[i];
            if (row->dec && k->step > row->dec_step)
                break;
            int contact = k->events != (i ? rec[i - 1].events : ev_start);
            if (contact)
                row->last_contact = k->t;
            double d = k->d_origin;
            if (isnan(d) || contact || isnan(low))
                low = d;
            else if (d - low > stop->stretch_tolerance) {
                row->last_stretch = k->t;
                low = d;
            } else if (d < low)
                low = d;
            double interval = (double)(k->step - (k->step - 1) / every * every) * dust_sim_dt(s);
            if (k->inel - inel_prev > stop->dissipation_rate * ekin0 * interval / row->t_r)
                row->last_dissip = k->t;
            inel_prev = k->inel;
            if (row->dec && k->step == row->dec_step)
                row->dec_cpu = k->cpu;
        }
    }
    free(rec);
    dust_job_destroy(&j);
    return rc;
}

/* ------------------------------------------------------ list, task, table */

static int cmd_list(int quick)
{
    int n;
    const bcase *c = plan_cases(quick, &n);
    /* cost ~ N steps ~ phi R^3 (R / v) */
    int order[64];
    for (int i = 0; i < n; i++)
        order[i] = i;
    for (int i = 0; i < n; i++)
        for (int k = i + 1; k < n; k++) {
            double ci = c[order[i]].phi * pow(c[order[i]].radius, 4) / c[order[i]].v;
            double ck = c[order[k]].phi * pow(c[order[k]].radius, 4) / c[order[k]].v;
            if (ck > ci) {
                int t = order[i];
                order[i] = order[k];
                order[k] = t;
            }
        }
    for (int i = 0; i < n; i++)
        printf("%g %g %g %u\n", c[order[i]].radius, c[order[i]].phi, c[order[i]].v, c[order[i]].seed);
    return 0;
}

static const char *row_header = "radius,phi,v,seed,n_total,n_target,n_projectile,t_r,t_touch,t_max,steps_full,"
                                "cpu_full,nlar_full,class_full,dec,dec_step,dec_t,dec_cpu,dec_nlar,dec_class,"
                                "last_contact,last_stretch,last_dissip,old,old_t,old_cpu,old_nlar,old_class,"
                                "settled_t";

static void row_write(FILE *out, const case_row *r)
{
    fprintf(out, "%s\n", row_header);
    fprintf(out,
            "%g,%g,%g,%u,%zu,%zu,%zu,%.17g,%.17g,%.17g,%lld,%.6g,%zu,%s,%d,%lld,%.17g,%.6g,%zu,%s,%.17g,%.17g,%.17g,"
            "%d,%.17g,%.6g,%zu,%s,%.17g\n",
            r->c.radius, r->c.phi, r->c.v, r->c.seed, r->n_total, r->n_target, r->n_projectile, r->t_r, r->t_touch,
            r->t_max, (long long)r->steps_full, r->cpu_full, r->nlar_full, r->class_full, r->dec,
            (long long)r->dec_step, r->dec_t, r->dec_cpu, r->dec_nlar, r->dec_class, r->last_contact, r->last_stretch,
            r->last_dissip, r->old, r->old_t, r->old_cpu, r->old_nlar, r->old_class, r->settled_t);
}

/* The fields a case row (stopping.csv) and a run row (stopping_runs.csv)
 * share, at the same columns: the case, sizes, times, the full run's steps,
 * N_lar and class (columns 0-10 and 12-13), and the decision's flag, step and
 * time (14-16).  A macro, as the two rows are different structures with
 * these members of the same names. */
#define ROW_PARSE_COMMON(r, f)                                                                                   \
    do {                                                                                                         \
        (r)->c.radius = atof((f)[0]);                                                                            \
        (r)->c.phi = atof((f)[1]);                                                                               \
        (r)->c.v = atof((f)[2]);                                                                                 \
        (r)->c.seed = (unsigned)atoi((f)[3]);                                                                    \
        (r)->n_total = (size_t)atoll((f)[4]);                                                                    \
        (r)->n_target = (size_t)atoll((f)[5]);                                                                   \
        (r)->n_projectile = (size_t)atoll((f)[6]);                                                               \
        (r)->t_r = atof((f)[7]);                                                                                 \
        (r)->t_touch = atof((f)[8]);                                                                             \
        (r)->t_max = atof((f)[9]);                                                                               \
        (r)->steps_full = atoll((f)[10]);                                                                        \
        (r)->nlar_full = (size_t)atoll((f)[12]);                                                                 \
        snprintf((r)->class_full, sizeof (r)->class_full, "%s", (f)[13]);                                        \
        (r)->dec = atoi((f)[14]);                                                                                \
        (r)->dec_step = atoll((f)[15]);                                                                          \
        (r)->dec_t = atof((f)[16]);                                                                              \
    } while (0)

/* One data line of a row file or of stopping.csv: 29 fields, or 30 with the
 * revision (stopping.csv). */
static int row_parse(char *line, case_row *r)
{
    char *f[40];
    int nf = bench_split(line, f, 40);
    if (nf != 29 && nf != 30)
        return -1;
    memset(r, 0, sizeof *r);
    ROW_PARSE_COMMON(r, f);
    r->cpu_full = atof(f[11]);
    r->dec_cpu = atof(f[17]);
    r->dec_nlar = (size_t)atoll(f[18]);
    snprintf(r->dec_class, sizeof r->dec_class, "%s", f[19]);
    r->last_contact = atof(f[20]);
    r->last_stretch = atof(f[21]);
    r->last_dissip = atof(f[22]);
    r->old = atoi(f[23]);
    r->old_t = atof(f[24]);
    r->old_cpu = atof(f[25]);
    r->old_nlar = (size_t)atoll(f[26]);
    snprintf(r->old_class, sizeof r->old_class, "%s", f[27]);
    r->settled_t = atof(f[28]);
    if (nf == 30)
        snprintf(r->revision, sizeof r->revision, "%s", f[29]);
    return 0;
}

static int row_read(const char *path, case_row *r)
{
    FILE *in = fopen(path, "r");
    if (!in)
        return -1;
    char line[2048];
    int ok = -1;
    if (fgets(line, sizeof line, in) && fgets(line, sizeof line, in))
        ok = row_parse(line, r);
    fclose(in);
    return ok;
}

static int cmd_task(const char *raw, int nw, char **w)
{
    if (nw != 4)
        return -1;
    bcase c = {atof(w[0]), atof(w[1]), atof(w[2]), (unsigned)atoi(w[3])};
    char name[128], tmp[1024], fin[1024], ttmp[1024], tfin[1024];
    case_name(&c, name, sizeof name);
    snprintf(tmp, sizeof tmp, "%s/.%s.tmp", raw, name);
    snprintf(fin, sizeof fin, "%s/%s.csv", raw, name);
    snprintf(ttmp, sizeof ttmp, "%s/trace/.%s.tmp", raw, name);
    snprintf(tfin, sizeof tfin, "%s/trace/%s.csv", raw, name);
    char tdir[1024];
    snprintf(tdir, sizeof tdir, "%s/trace", raw);
    mkdir(tdir, 0777);
    FILE *trace = fopen(ttmp, "w");
    if (!trace) {
        fprintf(stderr, "task: cannot write %s: %s\n", ttmp, strerror(errno));
        return -1;
    }
    case_row r;
    int rc = run_case(&c, trace, &r);
    if (fclose(trace) != 0)
        rc = -1;
    FILE *out = rc == 0 ? fopen(tmp, "w") : NULL;
    if (rc == 0 && !out)
        rc = -1;
    if (out) {
        row_write(out, &r);
        if (fclose(out) != 0)
            rc = -1;
    }
    if (rc == 0 && (rename(ttmp, tfin) != 0 || rename(tmp, fin) != 0)) {
        fprintf(stderr, "task: cannot rename: %s\n", strerror(errno));
        rc = -1;
    }
    if (rc != 0) {
        remove(tmp);
        remove(ttmp);
    } else {
        fprintf(stderr, "stopping: %s: %s N_lar %zu at t_max; decided at %.2f T_R (N_lar %zu); %.0f CPU s\n", name,
                r.class_full, r.nlar_full, r.dec ? r.dec_t / r.t_r : NAN, r.dec_nlar, r.cpu_full);
    }
    return rc;
}

static int by_case(const void *a, const void *b)
{
    const case_row *x = a, *y = b;
    if (x->c.radius != y->c.radius)
        return x->c.radius < y->c.radius ? -1 : 1;
    if (x->c.phi != y->c.phi)
        return x->c.phi < y->c.phi ? -1 : 1;
    if (x->c.v != y->c.v)
        return x->c.v < y->c.v ? -1 : 1;
    return (x->c.seed > y->c.seed) - (x->c.seed < y->c.seed);
}

/* "1.23" in units of T_R, or "-" for a negative (absent) time. */
static const char *in_tr(char *buf, size_t cap, double t, double t_r)
{
    if (!(t >= 0))
        return "-";
    snprintf(buf, cap, "%.2f", t / t_r);
    return buf;
}

static int same_case(const bcase *a, const bcase *b)
{
    return a->radius == b->radius && a->phi == b->phi && a->v == b->v && a->seed == b->seed;
}

/* The rows of a previous stopping.csv whose case is not among rows[0..n):
 * a table can take the rows of the cases run now and keep the others. */
static int keep_rows(const char *path, case_row *rows, int n, int cap)
{
    FILE *in = fopen(path, "r");
    if (!in) {
        fprintf(stderr, "table: cannot read %s: %s\n", path, strerror(errno));
        return -1;
    }
    char line[2048];
    int n0 = n, lineno = 0;
    while (fgets(line, sizeof line, in)) {
        if (++lineno == 1)
            continue; /* header */
        case_row r;
        if (row_parse(line, &r) != 0) {
            fprintf(stderr, "table: %s:%d: not a row\n", path, lineno);
            fclose(in);
            return -1;
        }
        int dup = 0;
        for (int i = 0; i < n0 && !dup; i++)
            dup = same_case(&rows[i].c, &r.c);
        if (dup)
            continue;
        if (n == cap) {
            fprintf(stderr, "table: more than %d rows\n", cap);
            fclose(in);
            return -1;
        }
        if (!r.revision[0])
            snprintf(r.revision, sizeof r.revision, "unknown");
        rows[n++] = r;
    }
    fclose(in);
    return n;
}

/* The collisions run by `dustdemd run` with when_decided off (stopping.sh
 * --add-run writes OUT/stopping_runs.csv from their result.json): what
 * result.json holds, the decision and the end. */
typedef struct run_row {
    bcase c;
    size_t n_total, n_target, n_projectile;
    double t_r, t_touch, t_max;
    int64_t steps_full;
    double wall_full;
    size_t nlar_full;
    char class_full[16];
    int dec;
    int64_t dec_step;
    double dec_t;
    size_t dec_nlar;
    char dec_class[16];
    double between_last; /* s: the contacts between target and projectile particles last changed */
    char scene[256];
} run_row;

static const char *runs_header = "radius,phi,v,seed,n_total,n_target,n_projectile,t_r,t_touch,t_max,steps_full,"
                                 "wall_full,nlar_full,class_full,dec,dec_step,dec_t,dec_nlar,dec_class,between_last,"
                                 "scene";

static int runs_read(const char *path, run_row *rows, int cap)
{
    FILE *in = fopen(path, "r");
    if (!in)
        return 0; /* none */
    char line[2048];
    int n = 0, lineno = 0;
    while (fgets(line, sizeof line, in)) {
        if (++lineno == 1) {
            if (strncmp(line, runs_header, strlen(runs_header)) != 0) {
                fprintf(stderr, "table: %s: not the header %s\n", path, runs_header);
                fclose(in);
                return -1;
            }
            continue;
        }
        char *f[24];
        if (bench_split(line, f, 24) != 21 || n == cap) {
            fprintf(stderr, "table: %s:%d: not a row\n", path, lineno);
            fclose(in);
            return -1;
        }
        run_row *r = &rows[n++];
        memset(r, 0, sizeof *r);
        ROW_PARSE_COMMON(r, f);
        r->wall_full = atof(f[11]);
        r->dec_nlar = (size_t)atoll(f[17]);
        snprintf(r->dec_class, sizeof r->dec_class, "%s", f[18]);
        r->between_last = atof(f[19]);
        snprintf(r->scene, sizeof r->scene, "%s", f[20]);
    }
    fclose(in);
    return n;
}

static int cmd_table(const char *raw, const char *outdir, int quick, const char *command, const char *machine,
                     const char *revision, const char *keep)
{
    DIR *dir = opendir(raw);
    if (!dir) {
        fprintf(stderr, "table: cannot open %s: %s\n", raw, strerror(errno));
        return -1;
    }
    static case_row rows[256];
    int n = 0;
    char path[2048];
    for (struct dirent *de = readdir(dir); de && n < 256; de = readdir(dir)) {
        size_t len = strlen(de->d_name);
        if (de->d_name[0] == '.' || len < 5 || strcmp(de->d_name + len - 4, ".csv") != 0)
            continue;
        snprintf(path, sizeof path, "%s/%s", raw, de->d_name);
        if (row_read(path, &rows[n]) == 0)
            n++;
        else
            fprintf(stderr, "table: cannot read %s\n", path);
    }
    closedir(dir);
    for (int i = 0; i < n; i++)
        snprintf(rows[i].revision, sizeof rows[i].revision, "%s", revision[0] ? revision : "unknown");
    int n_run = n;
    if (keep && (n = keep_rows(keep, rows, n, 256)) < 0)
        return -1;
    if (!n) {
        fprintf(stderr, "table: no rows in %s\n", raw);
        return -1;
    }
    qsort(rows, (size_t)n, sizeof rows[0], by_case);
    static run_row runs[64];
    snprintf(path, sizeof path, "%s/stopping_runs.csv", outdir);
    int n_runs = runs_read(path, runs, 64);
    if (n_runs < 0)
        return -1;

    snprintf(path, sizeof path, "%s/stopping.csv", outdir);
    FILE *csv = fopen(path, "w");
    if (!csv) {
        fprintf(stderr, "table: cannot write %s\n", path);
        return -1;
    }
    fprintf(csv, "%s,revision\n", row_header);
    for (int i = 0; i < n; i++) {
        const case_row *r = &rows[i];
        fprintf(csv,
                "%g,%g,%g,%u,%zu,%zu,%zu,%.6g,%.6g,%.6g,%lld,%.6g,%zu,%s,%d,%lld,%.6g,%.6g,%zu,%s,%.6g,%.6g,%.6g,%d,"
                "%.6g,%.6g,%zu,%s,%.6g,%s\n",
                r->c.radius, r->c.phi, r->c.v, r->c.seed, r->n_total, r->n_target, r->n_projectile, r->t_r,
                r->t_touch, r->t_max, (long long)r->steps_full, r->cpu_full, r->nlar_full, r->class_full, r->dec,
                (long long)r->dec_step, r->dec_t, r->dec_cpu, r->dec_nlar, r->dec_class, r->last_contact,
                r->last_stretch, r->last_dissip, r->old, r->old_t, r->old_cpu, r->old_nlar, r->old_class,
                r->settled_t, r->revision);
    }
    fclose(csv);

    int agree_new = 0, agree_old = 0, class_new = 0, class_old = 0, n_dec = 0, n_old = 0;
    double cpu_full = 0, cpu_new = 0, cpu_old = 0, steps_full = 0, steps_new = 0;
    int n_class[3] = {0, 0, 0};
    for (int i = 0; i < n; i++) {
        const case_row *r = &rows[i];
        /* undecided: the run goes to t_max and costs it all */
        int an = r->dec ? r->dec_nlar == r->nlar_full : 1;
        int ao = r->old ? r->old_nlar == r->nlar_full : 1;
        agree_new += an;
        agree_old += ao;
        class_new += r->dec ? strcmp(r->dec_class, r->class_full) == 0 : 1;
        class_old += r->old ? strcmp(r->old_class, r->class_full) == 0 : 1;
        n_dec += r->dec;
        n_old += r->old;
        cpu_full += r->cpu_full;
        cpu_new += r->dec ? r->dec_cpu : r->cpu_full;
        cpu_old += r->old ? r->old_cpu : r->cpu_full;
        steps_full += (double)r->steps_full;
        steps_new += r->dec ? (double)r->dec_step : (double)r->steps_full;
        n_class[strcmp(r->class_full, "sticking") == 0 ? 0 : strcmp(r->class_full, "bouncing") == 0 ? 1 : 2]++;
    }

    snprintf(path, sizeof path, "%s/stopping.md", outdir);
    FILE *md = fopen(path, "w");
    if (!md) {
        fprintf(stderr, "table: cannot write %s\n", path);
        return -1;
    }
    dust_scene def = dust_scene_default();
    def.kind = DUST_SETUP_COLLISION;
    def.collision.relative_velocity = 1.0;
    char err[256];
    if (dust_scene_resolve(&def, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "table: %s\n", err);
        fclose(md);
        return -1;
    }
    double r1 = def.material.radius;
    char date[32];
    time_t now = time(NULL);
    strftime(date, sizeof date, "%Y-%m-%d", gmtime(&now));
    fprintf(md, "# The stopping rule against full-length runs%s\n\n",
            quick ? " (quick check, not the committed table)" : "");
    /* the sources of the rows, in table order: "A (the rows R = ...)" */
    char revs[1024] = "";
    {
        const char *seen[16];
        int ns = 0;
        for (int i = 0; i < n && ns < 16; i++) {
            int k = 0;
            while (k < ns && strcmp(seen[k], rows[i].revision) != 0)
                k++;
            if (k == ns)
                seen[ns++] = rows[i].revision;
        }
        for (int k = 0; k < ns; k++) {
            size_t len = strlen(revs);
            if (ns == 1) {
                snprintf(revs + len, sizeof revs - len, "%s", seen[k]);
                break;
            }
            int cnt = 0;
            for (int i = 0; i < n; i++)
                cnt += strcmp(rows[i].revision, seen[k]) == 0;
            snprintf(revs + len, sizeof revs - len, "%s%s (%d rows)", k ? ", " : "", seen[k], cnt);
        }
    }
    fprintf(md, "Generated on %s%s%s, source at commit %s, by\n\n    %s\n\n", date, machine[0] ? " on " : "",
            machine, revs, command);
    if (keep)
        fprintf(md,
                "(%d cases run by that command; the %d others kept from an earlier `stopping.csv`, each row "
                "with the source it was run at: its `revision` column.)\n\n",
                n_run, n - n_run);
    fprintf(md,
            "(`bench/stopping.c` measures, `bench/stopping.sh` runs the cases in parallel and writes this page and "
            "`stopping.csv`.) %d head-on collisions of two equal CPE aggregates (ice, full Wada model, no damping, "
            "h = %g with `%s` creation, gap 0.5 r1): %d stick, %d bounce, %d fragment at t_max. Every case runs "
            "once, to t_max = t_touch + 10 T_R (T_R = R_agg/v), with `when_decided` off; the job records its "
            "first decided check (`decision` in result.json). The rule only reads the state, so that record is "
            "bit for bit what a run that stops there gives (tests/regress/test_early_stop.c proves it, the whole "
            "state hashed), and the end of the same run is the full-length answer.\n\n",
            n, def.time_step, def.creation == DUST_CREATION_SUBSTEP ? "substep" : "boundary", n_class[0],
            n_class[1], n_class[2]);
    fprintf(md,
            "**The rule (dust.h `dust_stop`, core/job/outcome.c).** At every check (every %g T_R) the outcome is "
            "decided when (a) t >= t_touch + 2 T_R, (b) the last 0.5 T_R saw no *event*, and (c) one fragment "
            "remains, or every other fragment recedes from the largest, C1, and none is within %g r1 of it. "
            "Events: a contact created or deleted (**contact**); a rise by more than %g r1, since its last low, "
            "of the distance between the centres of mass of C1's particles that started in the target and in "
            "the projectile (**stretch**: the two halves receding through a bridge); a check interval in which "
            "the inelastic work grew by more than %g E_kin(0) per T_R (**dissipation**: a contact network still "
            "yielding at its limits, which creates and deletes no contacts). *§16 as written* is docs/model.md's "
            "rule evaluated on the same trajectory: contact events only, and (c) asked of C1 and C2 only.\n\n",
            def.stop.check_interval / dust_scene_crossing_time(&def), def.stop.separation_gap / r1,
            def.stop.stretch_tolerance / r1, def.stop.dissipation_rate);
    fprintf(md,
            "Columns: the class and N_lar at t_max; *settled*: the last check at which N_lar changed; each "
            "rule's decision time, its N_lar and whether it equals the full-length one; *last events*: the last "
            "contact / stretch / dissipation event before the stronger rule's decision (the test that held it "
            "back is the latest one, unless the decision came at t_touch + 2 T_R); *saved*: the share of the "
            "full run's steps and CPU time a run that stops at the stronger rule's decision does not spend. "
            "Times in units of T_R from t = 0.\n\n");
    fprintf(md, "| R_agg/r1 | phi | v (m/s) | seed | N | at t_max | N_lar | settled | §16 as written: decided, N_lar "
                "| agrees | stronger rule: decided, N_lar | agrees | last events: contact / stretch / dissipation | "
                "steps saved | CPU saved | CPU s, full |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    char b[8][32];
    for (int i = 0; i < n; i++) {
        const case_row *r = &rows[i];
        char oldc[64], newc[64];
        if (r->old)
            snprintf(oldc, sizeof oldc, "%s, %zu", in_tr(b[0], sizeof b[0], r->old_t, r->t_r), r->old_nlar);
        else
            snprintf(oldc, sizeof oldc, "never");
        if (r->dec)
            snprintf(newc, sizeof newc, "%s, %zu", in_tr(b[1], sizeof b[1], r->dec_t, r->t_r), r->dec_nlar);
        else
            snprintf(newc, sizeof newc, "never");
        fprintf(md, "| %g | %g | %g | %u | %zu | %s | %zu | %s | %s | %s | %s | %s | %s / %s / %s | %.0f %% | %.0f %% | "
                    "%.0f |\n",
                r->c.radius, r->c.phi, r->c.v, r->c.seed, r->n_total, r->class_full, r->nlar_full,
                in_tr(b[2], sizeof b[2], r->settled_t, r->t_r), oldc,
                !r->old ? "-" : r->old_nlar == r->nlar_full ? "yes" : "**no**", newc,
                !r->dec ? "-" : r->dec_nlar == r->nlar_full ? "yes" : "**no**",
                in_tr(b[3], sizeof b[3], r->last_contact, r->t_r), in_tr(b[4], sizeof b[4], r->last_stretch, r->t_r),
                in_tr(b[5], sizeof b[5], r->last_dissip, r->t_r),
                r->dec ? 100.0 * (1.0 - (double)r->dec_step / (double)r->steps_full) : 0.0,
                r->dec ? 100.0 * (1.0 - r->dec_cpu / r->cpu_full) : 0.0, r->cpu_full);
    }
    fprintf(md,
            "\n**Summary.** The stronger rule decided in %d of %d cases; N_lar at its decision equals the "
            "full-length N_lar in %d of %d cases and the class in %d of %d (an undecided case runs to t_max and "
            "agrees by construction). §16 as written decided in %d, with the same N_lar in %d of %d and the same "
            "class in %d of %d. Stopping at the stronger rule's decision saves %.0f %% of the steps and %.0f %% "
            "of the CPU time of the full-length runs (%.0f of %.0f CPU s over the set); §16 as written would "
            "save %.0f %% of the CPU time.\n",
            n_dec, n, agree_new, n, class_new, n, n_old, agree_old, n, class_old, n,
            100.0 * (1.0 - steps_new / steps_full), 100.0 * (1.0 - cpu_new / cpu_full), cpu_full - cpu_new,
            cpu_full, 100.0 * (1.0 - cpu_old / cpu_full));

    /* phi = 0.4, the study's filling factor (issue 19), with the runs below */
    int q = 0, q_stick = 0, q_dec = 0, q_agree = 0, q_class = 0, q_first = 0;
    double q_latest = 0, q_rmin = INFINITY, q_rmax = 0, q_settled = -1, q_bridges = -1;
    for (int i = 0; i < n + n_runs; i++) {
        const bcase *c = i < n ? &rows[i].c : &runs[i - n].c;
        if (fabs(c->phi - 0.4) > 1e-9)
            continue;
        int dec = i < n ? rows[i].dec : runs[i - n].dec;
        size_t dn = i < n ? rows[i].dec_nlar : runs[i - n].dec_nlar;
        size_t fn = i < n ? rows[i].nlar_full : runs[i - n].nlar_full;
        const char *dc = i < n ? rows[i].dec_class : runs[i - n].dec_class;
        const char *fc = i < n ? rows[i].class_full : runs[i - n].class_full;
        double t = i < n ? rows[i].dec_t : runs[i - n].dec_t, tr = i < n ? rows[i].t_r : runs[i - n].t_r;
        double t0 = (i < n ? rows[i].t_touch : runs[i - n].t_touch) + 2 * tr;
        double ci = def.stop.check_interval / dust_scene_crossing_time(&def) * tr;
        q++;
        q_stick += strcmp(fc, "sticking") == 0;
        q_dec += dec;
        q_agree += dec ? dn == fn : 1;
        q_class += dec ? strcmp(dc, fc) == 0 : 1;
        q_first += dec && t < t0 + 1.5 * ci;
        if (dec)
            q_latest = fmax(q_latest, t / tr);
        if (i < n)
            q_settled = fmax(q_settled, rows[i].settled_t / tr);
        else
            q_bridges = fmax(q_bridges, runs[i - n].between_last / tr);
        q_rmin = fmin(q_rmin, c->radius);
        q_rmax = fmax(q_rmax, c->radius);
    }
    char q_span[64];
    if (q_rmin == q_rmax)
        snprintf(q_span, sizeof q_span, "%g", q_rmin);
    else
        snprintf(q_span, sizeof q_span, "%g-%g", q_rmin, q_rmax);
    if (q)
        fprintf(md,
                "\n**At phi = 0.4**, the study's filling factor (R_agg/r1 = %s, this table and the one below): "
                "%d collisions, %d stick and %d bounce at t_max. The stronger rule decided in %d, with the "
                "full-length N_lar in %d of %d and the class in %d of %d; %d of its decisions came at the first "
                "check it allows (t_touch + 2 T_R: no event was seen in the 0.5 T_R before), the latest at %.2f "
                "T_R.",
                q_span, q, q_stick, q - q_stick, q_dec, q_agree, q, q_class, q, q_first, q_latest);
    if (q && q_settled >= 0)
        fprintf(md,
                " In the rows of this table N_lar last changed at %.2f T_R at the latest (*settled*)%s", q_settled,
                q_settled < 2.0 ? ", before the earliest decision the rule allows (2 T_R): in none did a bridge break "
                                  "or a fragment come off after the contact phase, the late change a decision would "
                                  "miss."
                                : ".");
    if (q && q_bridges >= 0)
        fprintf(md, " In the runs of the table below the bridges between the two aggregates settled by %.2f T_R.",
                q_bridges);
    if (q)
        fprintf(md, "\n");

    if (n_runs > 0) {
        fprintf(md,
                "\n## R_agg/r1 >= 30, run by dustdemd run\n\n"
                "The same scene (ice, full Wada model, no damping, h = 0.05, `substep` creation, gap 0.5 r1, CPE "
                "with equilibrium spacing) run by `dustdemd run SCENE --out DIR --threads 1` with "
                "`\"stop\": {\"when_decided\": false}` to its t_max (t_touch + 10 T_R unless the row says less: "
                "*t_max*, in T_R); SCENE is in "
                "`bench/stopping_runs/`, and `bash bench/stopping.sh --add-run DIR SCENE` takes the row from "
                "DIR/result.json into `stopping_runs.csv`. result.json holds the decision (its `decision` record) "
                "and the end, not the per-check record, so *settled*, §16 as written and the last events are not "
                "here; *bridges settled* is the last row of DIR/diagnostics.csv (every 0.025 T_R) at which the "
                "count of contacts between target- and projectile-origin particles changed, a bridge made or "
                "broken. The time is the run's wall-clock time (one thread, on a machine shared with other jobs), "
                "not its CPU time.\n\n"
                "| R_agg/r1 | phi | v (m/s) | seed | N | t_max | at t_max | N_lar | bridges settled | stronger rule: "
                "decided, N_lar | class | agrees | steps saved | wall s, full | SCENE |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        int r_agree = 0, r_dec = 0;
        double r_latest = 0;
        for (int i = 0; i < n_runs; i++) {
            const run_row *r = &runs[i];
            char newc[64];
            if (r->dec)
                snprintf(newc, sizeof newc, "%s, %zu", in_tr(b[1], sizeof b[1], r->dec_t, r->t_r), r->dec_nlar);
            else
                snprintf(newc, sizeof newc, "never");
            int ag = r->dec_nlar == r->nlar_full && strcmp(r->dec_class, r->class_full) == 0;
            r_dec += r->dec;
            r_agree += r->dec ? ag : 1;
            if (r->dec)
                r_latest = fmax(r_latest, r->dec_t / r->t_r);
            fprintf(md, "| %g | %g | %g | %u | %zu | %s | %s | %zu | %s | %s | %s | %s | %.0f %% | %.0f | `%s` |\n",
                    r->c.radius, r->c.phi, r->c.v, r->c.seed, r->n_total,
                    in_tr(b[3], sizeof b[3], r->t_max, r->t_r), r->class_full, r->nlar_full,
                    in_tr(b[2], sizeof b[2], r->between_last, r->t_r), newc,
                    r->dec ? r->dec_class : "-", !r->dec ? "-" : ag ? "yes" : "**no**",
                    r->dec ? 100.0 * (1.0 - (double)r->dec_step / (double)r->steps_full) : 0.0, r->wall_full,
                    r->scene);
        }
        fprintf(md,
                "\nDecided in %d of %d, the latest at %.2f T_R; N_lar and class at the decision equal the full-length "
                "ones in %d of %d.\n",
                r_dec, n_runs, r_latest, r_agree, n_runs);
    }
    fclose(md);
    fprintf(stderr, "table: %d cases; wrote %s/stopping.csv and %s/stopping.md\n", n, outdir, outdir);
    return 0;
}

static void usage(void)
{
    fprintf(stderr, "usage: bench_stopping list [--quick]\n"
                    "       bench_stopping task --raw DIR R PHI V SEED\n"
                    "       bench_stopping table --raw DIR --out DIR [--quick] [--command TEXT] [--machine TEXT] "
                    "[--revision TEXT] [KEEP.csv]\n");
}

int main(int argc, char **argv)
{
    bench_args a = bench_parse(argc, argv, "bash bench/stopping.sh");
    if (!strcmp(a.verb, "list") && a.nw == 0)
        return cmd_list(a.quick);
    if (!strcmp(a.verb, "task") && a.raw)
        return cmd_task(a.raw, a.nw, a.words) ? 1 : 0;
    if (!strcmp(a.verb, "table") && a.raw && a.outdir && a.nw <= 1)
        return cmd_table(a.raw, a.outdir, a.quick, a.command, a.machine, a.revision, a.nw ? a.words[0] : NULL) ? 1
                                                                                                              : 0;
    usage();
    return 2;
}
