/*
 * search.h -- libdustsearch: where a yes/no outcome changes along one
 * number x, found with few runs (issue 20; docs/search.md).
 *
 * The model.  An outcome y (1 = "success", e.g. the aggregates stick; 0 =
 * anything else) at x has
 *
 *     P(y = 1 | x) = lapse/2 + (1 - lapse) Phi(z_t + s (x_c - x) / sigma)
 *
 * Phi the standard normal CDF, z_t chosen so that P(y = 1 | x_c) = target
 * (z_t = 0 when target = 0.5), s = +1 when success lies below x_c (P falls
 * with x) and -1 when above (P rises).  The posterior of (x_c, sigma, s) is
 * kept on a grid: x_c at the centres of n_xc equal cells of [lo, hi]
 * (uniform prior), sigma at n_sigma log-spaced values in [sigma_min,
 * sigma_max] (uniform prior in ln sigma), s in {+1, -1} (prior p_falling for
 * +1).  Summaries of x_c treat its density as constant within each cell.
 *
 * The chooser.  The next x is the candidate (every ceil(n_xc / 101)-th
 * x_c grid centre, centred on the range: 101 of the default 201) with the
 * largest expected information gain about the threshold -- (x_c, s), sigma
 * marginalised: the "psi-marginal" criterion of the QUEST+/Psi family; the
 * direction s is kept in the target because with it unknown a single
 * outcome tells nothing about x_c alone -- per unit of expected cost
 * (cost(x) from the caller; 1 when none).  Ties go to the lowest x.  Points
 * chosen but not yet finished ("pending") enter by their unknown outcomes:
 * the gain is the mutual information of x_c and y(x) *given* the pending
 * outcomes (exact sum over their 2^p outcome combinations for p <= 6,
 * a fixed, seeded set of 64 joint draws from the predictive for more), so
 * a batch spreads instead of piling on one point.
 *
 * The slot rule (dust_search_plan).  A group has `budget` slots 1..budget
 * (0-based index k-1 in the arrays below).  Slots are chosen in order:
 *   - slots 1..batch from the prior alone, each given the ones before it as
 *     pending;
 *   - slot k > batch once slots 1..k-batch are all finished, from the
 *     outcomes of slots 1..k-batch and the pending x of slots
 *     k-batch+1..k-1 (their outcomes are not used even if already known),
 *   so every chosen x is a function of outcomes only, whatever the order in
 *   which runs finish, and a search resumes from its finished slots alone;
 *   - the group stops (chooses nothing more) at the first m >= 1 at which
 *     slots 1..m (all finished) hold at least min_runs outcomes (success or
 *     failure) and their posterior has sd(x_c) <= precision, or when the
 *     next slot would exceed budget.  min_runs guards the precision rule
 *     against a few outcomes that happen to be separable (every success on
 *     one side of every failure): the posterior then puts sigma at the
 *     bottom of its grid and the gap between the outcomes becomes the
 *     interval, however wide the true transition is (docs/search.md).  Slots chosen before the
 *     stop still run; their outcomes enter the final posterior.
 * A "void" slot (a run that failed or was cancelled) is finished without
 * an outcome: it contributes nothing and still uses budget.
 *
 * Chosen x are rounded to lo + n (hi - lo) 1e-9 (dust_search_round, the
 * arithmetic of proto_campaign_search_round, bit for bit) so that a caller printing them "%.17g" writes the same text everywhere.
 * An observation within (hi - lo) 1e-9 of a grid centre is evaluated at
 * that centre (precomputed table), any other exactly.
 *
 * Determinism: every function is a pure function of its arguments
 * (IEEE-754 double, no threads, no global state); the same inputs give
 * bitwise the same outputs.
 *
 * Errors: functions return DUST_SEARCH_OK, or DUST_SEARCH_EINVAL with
 * msg (when not NULL, cap bytes, NUL-terminated) naming the field
 * ("search.budget: must be 1 to 1000, got 0"), or DUST_SEARCH_ENOMEM.
 * The numeric values equal DUST_OK, DUST_EINVAL and DUST_ENOMEM of
 * core/dust.h.  On error outputs are untouched.  The library uses libc and
 * libm only: no I/O, no printing, no exit.
 */
#ifndef DUST_SEARCH_H
#define DUST_SEARCH_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DUST_SEARCH_MAX_BUDGET 1000   /* slots per group */
#define DUST_SEARCH_MAX_BATCH 32      /* slots in flight per group (PROTO_CAMPAIGN_SEARCH_MAX_BATCH) */
#define DUST_SEARCH_MAX_NXC 4001      /* x_c grid */
#define DUST_SEARCH_MAX_NSIGMA 200    /* sigma grid */
#define DUST_SEARCH_MAX_GROUPS 1000   /* groups of a pooled fit */

/* Defaults that dust_search_spec_init fills in. */
#define DUST_SEARCH_DEFAULT_LAPSE 0.02
#define DUST_SEARCH_DEFAULT_NXC 201
#define DUST_SEARCH_DEFAULT_NSIGMA 24
#define DUST_SEARCH_DEFAULT_MIN_RUNS 16

typedef enum dust_search_status {
    DUST_SEARCH_OK = 0,
    DUST_SEARCH_EINVAL = 1, /* a field out of range or inconsistent (msg names it) */
    DUST_SEARCH_ENOMEM = 2  /* allocation failed */
} dust_search_status;

/* Relative cost of a run at x (> 0 and finite; e.g. particles x steps,
 * which for a CPE aggregate grows with the filling factor).  Must be a pure
 * function of x for the search to stay deterministic. */
typedef double (*dust_search_cost_fn)(double x, void *ctx);

/* One group's search.  Fill with dust_search_spec_init, then set at least
 * lo, hi, budget, batch, precision (the campaign file's search block). */
typedef struct dust_search_spec {
    double lo, hi;        /* "search.range": lo < hi, finite */
    double target;        /* "search.target": P(success) that defines x_c, (0, 1); default 0.5 */
    unsigned budget;      /* "search.budget": slots, 1 .. DUST_SEARCH_MAX_BUDGET */
    unsigned batch;       /* "search.batch": slots in flight, 1 .. min(budget, DUST_SEARCH_MAX_BATCH); default 1 */
    double precision;     /* "search.precision": stop at sd(x_c) <= precision; > 0 */
    unsigned min_runs;    /* "search.min_runs": the precision rule needs at least this many outcomes,
                             0 .. DUST_SEARCH_MAX_BUDGET (above budget: only the budget stops);
                             default 16 */
    double lapse;         /* "search.lapse": [0, 0.5); default 0.02; the model uses
                             min(lapse, target, 1 - target) */
    double p_falling;     /* "search.p_falling": prior P(s = +1, success below x_c), (0, 1); default 0.5 */
    double sigma_min;     /* "search.sigma_min": 0 = default (hi - lo) / 100 */
    double sigma_max;     /* "search.sigma_max": 0 = default (hi - lo) / 2; sigma_min <= sigma_max */
    unsigned n_xc;        /* "search.n_xc": x_c cells, 3 .. DUST_SEARCH_MAX_NXC; default 201 */
    unsigned n_sigma;     /* "search.n_sigma": sigma values, 1 .. DUST_SEARCH_MAX_NSIGMA; default 24 */
    dust_search_cost_fn cost; /* NULL: every run costs 1 */
    void *cost_ctx;           /* passed to cost */
} dust_search_spec;

/* The state of one slot. */
typedef enum dust_search_state {
    DUST_SEARCH_UNCHOSEN = 0, /* not chosen yet (x unused) */
    DUST_SEARCH_PENDING,      /* chosen (x set), outcome not known yet */
    DUST_SEARCH_SUCCESS,      /* finished, outcome 1 (e.g. sticking) */
    DUST_SEARCH_FAILURE,      /* finished, outcome 0 (bouncing, fragmentation, ...) */
    DUST_SEARCH_VOID          /* finished without an outcome (run failed or cancelled) */
} dust_search_state;

typedef struct dust_search_slot {
    double x;                 /* the chosen x (ignored when UNCHOSEN) */
    dust_search_state state;
} dust_search_slot;

/* Posterior summary of one group. */
typedef struct dust_search_summary {
    unsigned n_success, n_failure;  /* outcomes used */
    double mean, sd;                /* of x_c */
    double median;
    double ci68[2], ci95[2];        /* equal-tailed credible intervals of x_c */
    double sigma_mean;              /* posterior mean of sigma */
    double sigma_ci68[2];           /* its 16 % / 84 % quantiles (grid values) */
    double p_falling;               /* P(s = +1 | data): success below x_c */
    double p_edge_lo, p_edge_hi;    /* P(x_c in the lowest / highest 5 % of the range):
                                       large when the threshold may lie outside it */
} dust_search_summary;

typedef enum dust_search_phase {
    DUST_SEARCH_SEARCHING = 0,      /* more slots will be chosen (now or when runs finish) */
    DUST_SEARCH_STOP_PRECISION,     /* stopped: sd(x_c) <= precision at slot stop_m */
    DUST_SEARCH_STOP_BUDGET         /* stopped: every slot chosen */
} dust_search_phase;

/* What dust_search_plan decided. */
typedef struct dust_search_plan_out {
    unsigned n_new;                       /* slots chosen by this call (0 .. batch) */
    unsigned first_new;                   /* 0-based index of the first; they are consecutive */
    double x[DUST_SEARCH_MAX_BATCH];      /* their x, rounded (dust_search_round) */
    unsigned n_chosen;                    /* slots chosen, these included */
    unsigned n_finished;                  /* SUCCESS + FAILURE + VOID */
    dust_search_phase phase;
    unsigned stop_m;                      /* STOP_PRECISION: the m (1-based) of the rule; else 0 */
    bool done;                            /* stopped and every chosen slot finished */
} dust_search_plan_out;

/* The pooled fit x_c(g) = a + b ln(g / g_ref) across groups (g_ref the
 * geometric mean of the g), the line meeting every group's x_c exactly:
 * posterior of (a, b) on a grid proportional to the product of the groups'
 * x_c densities at the line (uniform prior on a in [lo, hi] and on b in
 * [-B, B], B = (hi - lo) / (ln g_max - ln g_min); lines leaving [lo, hi] at
 * some group have zero density there). */
typedef struct dust_search_pooled_out {
    double g_ref;                   /* the reference g (geometric mean) */
    double a_mean, a_sd, a_ci95[2]; /* x_c at g_ref */
    double b_mean, b_sd;            /* slope d x_c / d ln g */
    double b_ci68[2], b_ci95[2];
    double p_b_negative;            /* P(b < 0 | data): x_c falls with g */
} dust_search_pooled_out;

/* Sets the defaults above; lo, hi, budget, precision zero (to be set),
 * batch 1, cost NULL. */
void dust_search_spec_init(dust_search_spec *spec);

/* Checks every field (msg names the first bad one: "search.range",
 * "search.target", "search.budget", "search.batch", "search.precision",
 * "search.min_runs",
 * "search.lapse", "search.p_falling", "search.sigma_min",
 * "search.sigma_max", "search.n_xc", "search.n_sigma"). */
dust_search_status dust_search_check(const dust_search_spec *spec, char *msg, size_t cap);

/* The centre of x_c cell i (0 .. n_xc - 1): lo + (i + 1/2)(hi - lo)/n_xc. */
double dust_search_xc_at(const dust_search_spec *spec, unsigned i);

/* x clamped to [lo, hi] and rounded to lo + n (hi - lo) 1e-9 (NaN stays NaN). */
double dust_search_round(const dust_search_spec *spec, double x);

/* The slot rule above.  slots[0 .. n_slots-1] (n_slots <= budget; slots
 * beyond n_slots count as UNCHOSEN) must be chosen as a prefix (no chosen
 * slot after an unchosen one), chosen x finite within [lo, hi].  Says
 * which slots to choose now, with their x, and where the group stands.
 * Does not modify slots. */
dust_search_status dust_search_plan(const dust_search_spec *spec, const dust_search_slot *slots, size_t n_slots,
                                    dust_search_plan_out *out, char *msg, size_t cap);

/* The posterior from the SUCCESS and FAILURE slots among slots[0 .. n-1]
 * (any order; other states ignored), summarised into *out.  marginal
 * (NULL or n_xc doubles) receives the posterior mass of each x_c cell
 * (summing to 1). */
dust_search_status dust_search_posterior(const dust_search_spec *spec, const dust_search_slot *slots, size_t n,
                                         dust_search_summary *out, double *marginal, char *msg, size_t cap);

/* The posterior of P(y = 1 | x) at x[0 .. nx-1] (the figure's band): its
 * mean, and its (1-level)/2 and (1+level)/2 quantiles (level in (0, 1),
 * e.g. 0.95) into mean[], lo[], hi[] (each nx doubles; lo, hi may be NULL). */
dust_search_status dust_search_curve(const dust_search_spec *spec, const dust_search_slot *slots, size_t n,
                                     const double *x, size_t nx, double level, double *mean, double *lo,
                                     double *hi, char *msg, size_t cap);

/* The pooled fit above from n_groups (2 .. DUST_SEARCH_MAX_GROUPS) groups
 * at g[i] > 0 (at least two distinct) with x_c cell masses marginal[i]
 * (n_xc doubles each, as dust_search_posterior gives; every group on the
 * grid of spec). */
dust_search_status dust_search_pooled(const dust_search_spec *spec, size_t n_groups, const double *g,
                                      const double *const *marginal, dust_search_pooled_out *out, char *msg,
                                      size_t cap);

/* A static name: "searching", "precision", "budget". */
const char *dust_search_phase_name(dust_search_phase phase);

/* A static name: "unchosen", "pending", "success", "failure", "void". */
const char *dust_search_state_name(dust_search_state state);

#ifdef __cplusplus
}
#endif
#endif /* DUST_SEARCH_H */
