/*
 * search_synthetic.c -- the threshold search on a known answer (issue 20,
 * evidence 1; docs/search.md).  No DEM: outcomes are drawn from a probit
 *
 *     P(success | x) = Phi((x_c - x) / sigma)       (falling; rising: Phi((x - x_c) / sigma))
 *
 * with known x_c and sigma.  Each replication runs the search of
 * search/search.h exactly as a campaign group does (dust_search_plan with
 * `batch` runs in flight, the oldest finishing first), to precision or
 * budget, then spends the same number of runs on a grid design (n evenly
 * spaced points over the range, one run each, cell centres) fitted by the
 * same posterior.  Outcome of slot k of replication r is u(r, k) < P(x_k):
 * u from a seeded splitmix64, so a rerun gives the same table.
 *
 *   bench_search_synthetic [--reps N] [--seed S] [--markdown]
 *
 * Prints per case and design: coverage of the 95 % and 68 % credible
 * intervals, bias and RMSE of the posterior mean, mean posterior sd, mean
 * runs (and the most), the fraction of searches stopped by the precision
 * rule (the rest spent the budget), the fraction whose final posterior
 * (the runs in flight at the stop included) has sd <= precision, and the
 * CPU seconds.  Not a test (nothing is asserted); docs/search.md shows it.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "search.h"

typedef struct bcase {
    const char *name;
    double xc, sigma;
    int falling;      /* 1: success below x_c */
    unsigned batch;
    double cost_power; /* cost(x) = x^p (0: uniform) */
} bcase;

static const bcase CASES[] = {
    {"phi-crit-like", 0.57, 0.02, 1, 2, 0},
    {"phi-crit-like, cost ~ x", 0.57, 0.02, 1, 2, 1},
    {"wide, rising", 0.47, 0.05, 0, 2, 0},
    {"sharp step", 0.62, 0.003, 1, 2, 0},
    {"batch 4", 0.57, 0.02, 1, 4, 0},
    {"near the edge", 0.43, 0.02, 1, 2, 0},
};

static uint64_t mix(uint64_t z)
{
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

/* u(r, k) in [0, 1): a function of the seed, case, replication and slot only */
static double draw(uint64_t seed, unsigned cs, unsigned rep, unsigned k, unsigned design)
{
    uint64_t z = mix(seed ^ mix(((uint64_t)cs << 48) ^ ((uint64_t)design << 40) ^ ((uint64_t)rep << 16) ^ k));
    return (double)(z >> 11) * 0x1.0p-53;
}

static double truth(const bcase *c, double x)
{
    double u = c->falling ? (c->xc - x) / c->sigma : (x - c->xc) / c->sigma;
    return 0.5 * erfc(-u / sqrt(2.0));
}

static double cost_pow(double x, void *ctx) { return pow(x, *(const double *)ctx); }

typedef struct tally {
    unsigned n;
    unsigned in95, in68, reached, stopped;
    unsigned max_runs;
    double bias, sq, sd, runs;
} tally;

static void add(tally *t, const dust_search_summary *s, double xc, unsigned runs, double precision, int stopped)
{
    t->n++;
    t->stopped += stopped;
    if (runs > t->max_runs)
        t->max_runs = runs;
    t->in95 += s->ci95[0] <= xc && xc <= s->ci95[1];
    t->in68 += s->ci68[0] <= xc && xc <= s->ci68[1];
    t->reached += s->sd <= precision;
    t->bias += s->mean - xc;
    t->sq += (s->mean - xc) * (s->mean - xc);
    t->sd += s->sd;
    t->runs += runs;
}

static void row(const char *cname, const char *design, const tally *t, double secs, int md)
{
    double n = t->n;
    char stop[16] = "-";
    if (strcmp(design, "search") == 0)
        snprintf(stop, sizeof stop, "%.3f", t->stopped / n);
    if (md)
        printf("| %s | %s | %.3f | %.3f | %+.4f | %.4f | %.4f | %.1f (%u) | %s | %.2f | %.1f |\n", cname, design,
               t->in95 / n, t->in68 / n, t->bias / n, sqrt(t->sq / n), t->sd / n, t->runs / n, t->max_runs, stop, t->reached / n,
               secs);
    else
        printf("%-26s %-7s cov95 %.3f cov68 %.3f bias %+.4f rmse %.4f sd %.4f runs %.1f (max %u) stopped %s "
               "sd<=precision %.2f cpu %.1f s\n",
               cname, design, t->in95 / n, t->in68 / n, t->bias / n, sqrt(t->sq / n), t->sd / n, t->runs / n,
               t->max_runs, stop, t->reached / n, secs);
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    unsigned reps = 1000;
    uint64_t seed = 20261222;
    int md = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--reps") == 0 && i + 1 < argc)
            reps = (unsigned)strtoul(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--markdown") == 0)
            md = 1;
        else {
            fprintf(stderr, "usage: bench_search_synthetic [--reps N] [--seed S] [--markdown]\n");
            return 2;
        }
    }
    if (md) {
        printf("| case | design | cover 95 %% | cover 68 %% | bias | RMSE | mean sd | mean runs (max) | stopped by precision | "
               "final sd <= precision | CPU s |\n");
        printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    }
    char msg[512];
    for (unsigned cs = 0; cs < sizeof CASES / sizeof CASES[0]; cs++) {
        const bcase *c = &CASES[cs];
        dust_search_spec sp;
        dust_search_spec_init(&sp);
        sp.lo = 0.40;
        sp.hi = 0.70;
        sp.target = 0.5;
        sp.budget = 40;
        sp.batch = c->batch;
        sp.precision = 0.02;
        double pw = c->cost_power;
        if (pw != 0) {
            sp.cost = cost_pow;
            sp.cost_ctx = &pw;
        }
        tally ts = {0}, tg = {0};
        double t_search = 0, t_grid = 0, cost_s = 0, cost_g = 0;
        dust_search_slot *sl = calloc(sp.budget, sizeof *sl);
        if (!sl)
            return 1;
        for (unsigned r = 0; r < reps; r++) {
            double t0 = cpu_now();
            memset(sl, 0, sp.budget * sizeof *sl);
            dust_search_plan_out o;
            for (;;) {
                if (dust_search_plan(&sp, sl, sp.budget, &o, msg, sizeof msg) != DUST_SEARCH_OK) {
                    fprintf(stderr, "plan: %s\n", msg);
                    return 1;
                }
                for (unsigned i = 0; i < o.n_new; i++) {
                    sl[o.first_new + i].x = o.x[i];
                    sl[o.first_new + i].state = DUST_SEARCH_PENDING;
                }
                if (o.done)
                    break;
                unsigned k = 0; /* the oldest pending run finishes */
                while (k < sp.budget && sl[k].state != DUST_SEARCH_PENDING)
                    k++;
                if (k == sp.budget) {
                    fprintf(stderr, "nothing pending and not done\n");
                    return 1;
                }
                sl[k].state = draw(seed, cs, r, k, 0) < truth(c, sl[k].x) ? DUST_SEARCH_SUCCESS : DUST_SEARCH_FAILURE;
            }
            dust_search_summary s;
            if (dust_search_posterior(&sp, sl, o.n_chosen, &s, NULL, msg, sizeof msg) != DUST_SEARCH_OK) {
                fprintf(stderr, "posterior: %s\n", msg);
                return 1;
            }
            add(&ts, &s, c->xc, o.n_chosen, sp.precision, o.phase == DUST_SEARCH_STOP_PRECISION);
            for (unsigned k = 0; k < o.n_chosen; k++)
                cost_s += pw != 0 ? pow(sl[k].x, pw) : 1;
            double t1 = cpu_now();
            /* the grid design with the same runs */
            unsigned n = o.n_chosen;
            for (unsigned k = 0; k < n; k++) {
                double x = sp.lo + ((double)k + 0.5) * (sp.hi - sp.lo) / n;
                sl[k].x = x;
                sl[k].state = draw(seed, cs, r, k, 1) < truth(c, x) ? DUST_SEARCH_SUCCESS : DUST_SEARCH_FAILURE;
                cost_g += pw != 0 ? pow(x, pw) : 1;
            }
            if (dust_search_posterior(&sp, sl, n, &s, NULL, msg, sizeof msg) != DUST_SEARCH_OK) {
                fprintf(stderr, "posterior: %s\n", msg);
                return 1;
            }
            add(&tg, &s, c->xc, n, sp.precision, 0);
            double t2 = cpu_now();
            t_search += t1 - t0;
            t_grid += t2 - t1;
        }
        free(sl);
        char name[96];
        snprintf(name, sizeof name, "%s (x_c %.3g, sigma %.3g, batch %u)", c->name, c->xc, c->sigma, c->batch);
        row(name, "search", &ts, t_search, md);
        row(name, "grid", &tg, t_grid, md);
        if (pw != 0 && !md)
            printf("%-26s cost per replication: search %.2f, grid %.2f (sum of x^%g)\n", "", cost_s / reps,
                   cost_g / reps, pw);
        else if (pw != 0)
            printf("| | cost (sum of x^%g) per replication | search %.2f, grid %.2f | | | | | | | | |\n", pw,
                   cost_s / reps, cost_g / reps);
        fflush(stdout);
    }
    return 0;
}
