/*
 * search.c -- libdustsearch (search.h): the grid posterior of a probit
 * threshold, the information-per-cost chooser with pending points, the slot
 * rule and the pooled fit.  libc + libm only; no I/O.
 */
#include "search.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define QUANTUM 1e-9          /* chosen x are rounded to lo + n (hi - lo) QUANTUM */
#define PROB_FLOOR 1e-300     /* a probability is never below this (log finite) */
#define ACTIVE_REL 1e-12      /* cells lighter than this x the heaviest are left out of the chooser */
#define EXACT_PENDING 6       /* up to this many pending points: exact sum over outcomes */
#define FANTASIES 64          /* beyond: this many seeded joint draws */
#define GAIN_FLOOR 0.25       /* a candidate needs this share of the best information (the cost-weighted chooser) */
#define POOLED_NB 201         /* slope grid of the pooled fit */

static void set_msg(char *msg, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void set_msg(char *msg, size_t cap, const char *fmt, ...)
{
    if (!msg || cap == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, cap, fmt, ap);
    va_end(ap);
}

static double phi_cdf(double u) { return 0.5 * erfc(-u / sqrt(2.0)); }

/* Phi^-1(p) by bisection: slow, exact to the last bits, deterministic. */
static double phi_inv(double p)
{
    double a = -40.0, b = 40.0;
    for (int it = 0; it < 200; it++) {
        double m = 0.5 * (a + b);
        if (m == a || m == b)
            break;
        if (phi_cdf(m) < p)
            a = m;
        else
            b = m;
    }
    return 0.5 * (a + b);
}

void dust_search_spec_init(dust_search_spec *spec)
{
    memset(spec, 0, sizeof *spec);
    spec->target = 0.5;
    spec->batch = 1;
    spec->lapse = DUST_SEARCH_DEFAULT_LAPSE;
    spec->p_falling = 0.5;
    spec->n_xc = DUST_SEARCH_DEFAULT_NXC;
    spec->n_sigma = DUST_SEARCH_DEFAULT_NSIGMA;
    spec->min_runs = DUST_SEARCH_DEFAULT_MIN_RUNS;
    spec->cost = NULL;
    spec->cost_ctx = NULL;
}

dust_search_status dust_search_check(const dust_search_spec *s, char *msg, size_t cap)
{
    if (!s) {
        set_msg(msg, cap, "search: no spec");
        return DUST_SEARCH_EINVAL;
    }
    if (!isfinite(s->lo) || !isfinite(s->hi) || !(s->lo < s->hi) || !isfinite(s->hi - s->lo)) {
        set_msg(msg, cap, "search.range: must be [lo, hi] with finite lo < hi, got [%.17g, %.17g]", s->lo, s->hi);
        return DUST_SEARCH_EINVAL;
    }
    if (!(s->lapse >= 0.0 && s->lapse < 0.5)) {
        set_msg(msg, cap, "search.lapse: must be in [0, 0.5), got %.17g", s->lapse);
        return DUST_SEARCH_EINVAL;
    }
    if (!(s->target > 0.0 && s->target < 1.0)) {
        set_msg(msg, cap, "search.target: must be in (0, 1), got %.17g", s->target);
        return DUST_SEARCH_EINVAL;
    }
    if (s->budget < 1 || s->budget > DUST_SEARCH_MAX_BUDGET) {
        set_msg(msg, cap, "search.budget: must be 1 to %d, got %u", DUST_SEARCH_MAX_BUDGET, s->budget);
        return DUST_SEARCH_EINVAL;
    }
    if (s->batch < 1 || s->batch > DUST_SEARCH_MAX_BATCH || s->batch > s->budget) {
        set_msg(msg, cap, "search.batch: must be 1 to %u (and at most search.budget), got %u",
                s->budget < DUST_SEARCH_MAX_BATCH ? s->budget : (unsigned)DUST_SEARCH_MAX_BATCH, s->batch);
        return DUST_SEARCH_EINVAL;
    }
    if (!(s->precision > 0.0) || !isfinite(s->precision)) {
        set_msg(msg, cap, "search.precision: must be > 0 and finite, got %.17g", s->precision);
        return DUST_SEARCH_EINVAL;
    }
    if (s->min_runs > DUST_SEARCH_MAX_BUDGET) {
        set_msg(msg, cap, "search.min_runs: must be 0 to %d, got %u", DUST_SEARCH_MAX_BUDGET, s->min_runs);
        return DUST_SEARCH_EINVAL;
    }
    if (!(s->p_falling > 0.0 && s->p_falling < 1.0)) {
        set_msg(msg, cap, "search.p_falling: must be in (0, 1), got %.17g", s->p_falling);
        return DUST_SEARCH_EINVAL;
    }
    if (!(s->sigma_min >= 0.0) || !isfinite(s->sigma_min)) {
        set_msg(msg, cap, "search.sigma_min: must be > 0 (or 0 for the default), got %.17g", s->sigma_min);
        return DUST_SEARCH_EINVAL;
    }
    if (!(s->sigma_max >= 0.0) || !isfinite(s->sigma_max)) {
        set_msg(msg, cap, "search.sigma_max: must be > 0 (or 0 for the default), got %.17g", s->sigma_max);
        return DUST_SEARCH_EINVAL;
    }
    double range = s->hi - s->lo;
    double smin = s->sigma_min > 0 ? s->sigma_min : range / 100;
    double smax = s->sigma_max > 0 ? s->sigma_max : range / 2;
    if (!(smin <= smax)) {
        set_msg(msg, cap, "search.sigma_max: must be at least search.sigma_min (%.17g), got %.17g", smin, smax);
        return DUST_SEARCH_EINVAL;
    }
    if (s->n_xc < 3 || s->n_xc > DUST_SEARCH_MAX_NXC) {
        set_msg(msg, cap, "search.n_xc: must be 3 to %d, got %u", DUST_SEARCH_MAX_NXC, s->n_xc);
        return DUST_SEARCH_EINVAL;
    }
    if (s->n_sigma < 1 || s->n_sigma > DUST_SEARCH_MAX_NSIGMA) {
        set_msg(msg, cap, "search.n_sigma: must be 1 to %d, got %u", DUST_SEARCH_MAX_NSIGMA, s->n_sigma);
        return DUST_SEARCH_EINVAL;
    }
    return DUST_SEARCH_OK;
}

double dust_search_xc_at(const dust_search_spec *s, unsigned i)
{
    return s->lo + ((double)i + 0.5) * ((s->hi - s->lo) / (double)s->n_xc);
}

double dust_search_round(const dust_search_spec *s, double x)
{
    /* the arithmetic of proto_campaign_search_round (proto/campaign.c), bit for bit */
    if (isnan(x))
        return x;
    double q = (s->hi - s->lo) * QUANTUM;
    if (!(x > s->lo))
        return s->lo;
    if (!(x < s->hi))
        return s->hi;
    double r = s->lo + nearbyint((x - s->lo) / q) * q;
    return r > s->hi ? s->hi : r;
}

const char *dust_search_phase_name(dust_search_phase p)
{
    switch (p) {
    case DUST_SEARCH_SEARCHING: return "searching";
    case DUST_SEARCH_STOP_PRECISION: return "precision";
    case DUST_SEARCH_STOP_BUDGET: return "budget";
    }
    return "?";
}

const char *dust_search_state_name(dust_search_state st)
{
    switch (st) {
    case DUST_SEARCH_UNCHOSEN: return "unchosen";
    case DUST_SEARCH_PENDING: return "pending";
    case DUST_SEARCH_SUCCESS: return "success";
    case DUST_SEARCH_FAILURE: return "failure";
    case DUST_SEARCH_VOID: return "void";
    }
    return "?";
}

/* ---- the model on its grid ---- */

typedef struct model {
    const dust_search_spec *spec;
    unsigned nx, ns;
    size_t ncell;   /* 2 ns nx; cell (s, j, i) at (s ns + j) nx + i; s = 0: +1 (falling), 1: -1 */
    double h, zt, range;
    double lapse;   /* min(spec lapse, target, 1 - target) */
    double *sig;    /* ns */
    double *xc;     /* nx */
    size_t nd;      /* 2 nx - 1 */
    double *p1;     /* [(s ns + j) nd + (d + nx - 1)]: P(y = 1) when x_c - x = d h */
    double *lp1, *lp0;
    double logprior[2];
} model;

static void model_free(model *m)
{
    free(m->sig);
    free(m->xc);
    free(m->p1);
    free(m->lp1);
    free(m->lp0);
    memset(m, 0, sizeof *m);
}

static double prob1(const model *m, unsigned s, unsigned j, double xc_minus_x)
{
    double sgn = s == 0 ? 1.0 : -1.0;
    double l = m->lapse;
    double p = l / 2 + (1.0 - l) * phi_cdf(m->zt + sgn * xc_minus_x / m->sig[j]);
    if (p < PROB_FLOOR)
        p = PROB_FLOOR;
    if (p > 1.0 - 1e-16)
        p = 1.0 - 1e-16;
    return p;
}

static dust_search_status model_init(model *m, const dust_search_spec *s, char *msg, size_t cap)
{
    memset(m, 0, sizeof *m);
    dust_search_status st = dust_search_check(s, msg, cap);
    if (st != DUST_SEARCH_OK)
        return st;
    m->spec = s;
    m->nx = s->n_xc;
    m->ns = s->n_sigma;
    m->ncell = (size_t)2 * m->ns * m->nx;
    m->range = s->hi - s->lo;
    m->h = m->range / (double)m->nx;
    m->nd = (size_t)2 * m->nx - 1;
    m->sig = malloc(m->ns * sizeof *m->sig);
    m->xc = malloc(m->nx * sizeof *m->xc);
    size_t nt = (size_t)2 * m->ns * m->nd;
    m->p1 = malloc(nt * sizeof *m->p1);
    m->lp1 = malloc(nt * sizeof *m->lp1);
    m->lp0 = malloc(nt * sizeof *m->lp0);
    if (!m->sig || !m->xc || !m->p1 || !m->lp1 || !m->lp0) {
        model_free(m);
        set_msg(msg, cap, "search: out of memory");
        return DUST_SEARCH_ENOMEM;
    }
    double smin = s->sigma_min > 0 ? s->sigma_min : m->range / 100;
    double smax = s->sigma_max > 0 ? s->sigma_max : m->range / 2;
    for (unsigned j = 0; j < m->ns; j++)
        m->sig[j] = m->ns == 1 ? smin : exp(log(smin) + (log(smax) - log(smin)) * (double)j / (double)(m->ns - 1));
    for (unsigned i = 0; i < m->nx; i++)
        m->xc[i] = dust_search_xc_at(s, i);
    m->lapse = s->lapse;
    if (m->lapse > s->target)
        m->lapse = s->target;
    if (m->lapse > 1.0 - s->target)
        m->lapse = 1.0 - s->target;
    m->zt = phi_inv((s->target - m->lapse / 2) / (1.0 - m->lapse));
    m->logprior[0] = log(s->p_falling);
    m->logprior[1] = log(1.0 - s->p_falling);
    for (unsigned j = 0; j < m->ns; j++)
        for (size_t d = 0; d < m->nd; d++) {
            size_t t = (size_t)j * m->nd + d;
            double diff = ((double)d - (double)(m->nx - 1)) * m->h;
            double p = prob1(m, 0, j, diff);
            m->p1[t] = p;
            m->lp1[t] = log(p);
            m->lp0[t] = log1p(-p);
        }
    /* s = -1 at d is s = +1 at -d (the same double: the argument is negated exactly) */
    for (unsigned j = 0; j < m->ns; j++)
        for (size_t d = 0; d < m->nd; d++) {
            size_t t = ((size_t)m->ns + j) * m->nd + d, u = (size_t)j * m->nd + (m->nd - 1 - d);
            m->p1[t] = m->p1[u];
            m->lp1[t] = m->lp1[u];
            m->lp0[t] = m->lp0[u];
        }
    return DUST_SEARCH_OK;
}

/* The grid centre x sits on (within the quantum), or -1. */
static long lattice_index(const model *m, double x)
{
    double f = (x - m->spec->lo) / m->h - 0.5;
    double n = nearbyint(f);
    if (n < 0 || n > (double)(m->nx - 1))
        return -1;
    if (fabs(x - m->xc[(size_t)n]) > m->range * QUANTUM)
        return -1;
    return (long)n;
}

/* P(y = 1 | x, cell) for every cell into out (ncell). */
static void prob1_all(const model *m, double x, double *out)
{
    long L = lattice_index(m, x);
    for (unsigned sd = 0; sd < 2; sd++)
        for (unsigned j = 0; j < m->ns; j++) {
            double *o = out + ((size_t)sd * m->ns + j) * m->nx;
            if (L >= 0) {
                const double *t = m->p1 + ((size_t)sd * m->ns + j) * m->nd + (m->nx - 1) - (size_t)L;
                for (unsigned i = 0; i < m->nx; i++)
                    o[i] = t[i];
            } else {
                for (unsigned i = 0; i < m->nx; i++)
                    o[i] = prob1(m, sd, j, m->xc[i] - x);
            }
        }
}

/* Adds log P(y | x, cell) to lw (ncell). */
static void add_loglik(const model *m, double x, int y, double *lw)
{
    long L = lattice_index(m, x);
    for (unsigned sd = 0; sd < 2; sd++)
        for (unsigned j = 0; j < m->ns; j++) {
            double *o = lw + ((size_t)sd * m->ns + j) * m->nx;
            if (L >= 0) {
                size_t off = ((size_t)sd * m->ns + j) * m->nd + (m->nx - 1) - (size_t)L;
                const double *t = (y ? m->lp1 : m->lp0) + off;
                for (unsigned i = 0; i < m->nx; i++)
                    o[i] += t[i];
            } else {
                for (unsigned i = 0; i < m->nx; i++) {
                    double p = prob1(m, sd, j, m->xc[i] - x);
                    o[i] += y ? log(p) : log1p(-p);
                }
            }
        }
}

/* The normalised posterior weights of the outcomes among slots[0..n-1]. */
static void posterior_weights(const model *m, const dust_search_slot *slots, size_t n, double *w)
{
    for (unsigned sd = 0; sd < 2; sd++)
        for (size_t c = 0; c < (size_t)m->ns * m->nx; c++)
            w[(size_t)sd * m->ns * m->nx + c] = m->logprior[sd];
    for (size_t k = 0; k < n; k++) {
        if (slots[k].state == DUST_SEARCH_SUCCESS)
            add_loglik(m, slots[k].x, 1, w);
        else if (slots[k].state == DUST_SEARCH_FAILURE)
            add_loglik(m, slots[k].x, 0, w);
    }
    double mx = -INFINITY;
    for (size_t c = 0; c < m->ncell; c++)
        if (w[c] > mx)
            mx = w[c];
    double sum = 0;
    for (size_t c = 0; c < m->ncell; c++) {
        w[c] = exp(w[c] - mx);
        sum += w[c];
    }
    for (size_t c = 0; c < m->ncell; c++)
        w[c] /= sum;
}

static void marginal_xc(const model *m, const double *w, double *marg)
{
    for (unsigned i = 0; i < m->nx; i++)
        marg[i] = 0;
    for (size_t r = 0; r < (size_t)2 * m->ns; r++)
        for (unsigned i = 0; i < m->nx; i++)
            marg[i] += w[r * m->nx + i];
}

/* Quantile q of a density constant on cells [x0 + i dx, x0 + (i+1) dx) with masses mass[0..n-1] (sum 1). */
static double cell_quantile(const double *mass, size_t n, double x0, double dx, double q)
{
    double cum = 0;
    for (size_t i = 0; i < n; i++) {
        if (mass[i] > 0 && cum + mass[i] >= q) {
            double f = (q - cum) / mass[i];
            if (f < 0)
                f = 0;
            if (f > 1)
                f = 1;
            return x0 + ((double)i + f) * dx;
        }
        cum += mass[i];
    }
    return x0 + (double)n * dx;
}

static void summarise(const model *m, const double *w, const double *marg, dust_search_summary *o)
{
    double mean = 0;
    for (unsigned i = 0; i < m->nx; i++)
        mean += marg[i] * m->xc[i];
    double var = 0;
    for (unsigned i = 0; i < m->nx; i++)
        var += marg[i] * (m->xc[i] - mean) * (m->xc[i] - mean);
    var += m->h * m->h / 12.0;
    o->mean = mean;
    o->sd = sqrt(var);
    double lo = m->spec->lo;
    o->median = cell_quantile(marg, m->nx, lo, m->h, 0.5);
    o->ci68[0] = cell_quantile(marg, m->nx, lo, m->h, 0.158655253931457);
    o->ci68[1] = cell_quantile(marg, m->nx, lo, m->h, 0.841344746068543);
    o->ci95[0] = cell_quantile(marg, m->nx, lo, m->h, 0.025);
    o->ci95[1] = cell_quantile(marg, m->nx, lo, m->h, 0.975);
    double smean = 0, pf = 0;
    double cums = 0;
    o->sigma_ci68[0] = o->sigma_ci68[1] = m->sig[m->ns - 1];
    bool got_lo = false, got_hi = false;
    for (unsigned j = 0; j < m->ns; j++) {
        double mj = 0;
        for (unsigned sd = 0; sd < 2; sd++) {
            const double *r = w + ((size_t)sd * m->ns + j) * m->nx;
            double t = 0;
            for (unsigned i = 0; i < m->nx; i++)
                t += r[i];
            mj += t;
            if (sd == 0)
                pf += t;
        }
        smean += mj * m->sig[j];
        cums += mj;
        if (!got_lo && cums >= 0.158655253931457) {
            o->sigma_ci68[0] = m->sig[j];
            got_lo = true;
        }
        if (!got_hi && cums >= 0.841344746068543) {
            o->sigma_ci68[1] = m->sig[j];
            got_hi = true;
        }
    }
    o->sigma_mean = smean;
    o->p_falling = pf;
    double elo = lo + 0.05 * m->range, ehi = m->spec->hi - 0.05 * m->range;
    o->p_edge_lo = o->p_edge_hi = 0;
    for (unsigned i = 0; i < m->nx; i++) {
        if (m->xc[i] < elo)
            o->p_edge_lo += marg[i];
        if (m->xc[i] > ehi)
            o->p_edge_hi += marg[i];
    }
}

static dust_search_status check_slots(const model *m, const dust_search_slot *slots, size_t n, bool prefix,
                                      char *msg, size_t cap)
{
    if (n > 0 && !slots) {
        set_msg(msg, cap, "search.slots: NULL with %zu slots", n);
        return DUST_SEARCH_EINVAL;
    }
    bool seen_unchosen = false;
    for (size_t k = 0; k < n; k++) {
        dust_search_state st = slots[k].state;
        if (st != DUST_SEARCH_UNCHOSEN && st != DUST_SEARCH_PENDING && st != DUST_SEARCH_SUCCESS &&
            st != DUST_SEARCH_FAILURE && st != DUST_SEARCH_VOID) {
            set_msg(msg, cap, "search.slots[%zu].state: not a slot state (%d)", k, (int)st);
            return DUST_SEARCH_EINVAL;
        }
        if (st == DUST_SEARCH_UNCHOSEN) {
            seen_unchosen = true;
            continue;
        }
        if (prefix && seen_unchosen) {
            set_msg(msg, cap, "search.slots[%zu].state: chosen after an unchosen slot (slots are chosen in order)",
                    k);
            return DUST_SEARCH_EINVAL;
        }
        if (!isfinite(slots[k].x) || slots[k].x < m->spec->lo || slots[k].x > m->spec->hi) {
            set_msg(msg, cap, "search.slots[%zu].x: must be finite within search.range [%.17g, %.17g], got %.17g", k,
                    m->spec->lo, m->spec->hi, slots[k].x);
            return DUST_SEARCH_EINVAL;
        }
    }
    return DUST_SEARCH_OK;
}

/* ---- the chooser ---- */

/* -sum v log v + (sum v) log(sum v), v >= 0 (unnormalised entropy term). */
static double fterm(const double *v, size_t n)
{
    double s = 0, e = 0;
    for (size_t i = 0; i < n; i++) {
        double a = v[i];
        if (a > 0) {
            s += a;
            e -= a * log(a);
        }
    }
    if (s > 0)
        e += s * log(s);
    return e;
}

static uint64_t splitmix64(uint64_t *st)
{
    uint64_t z = (*st += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double unif01(uint64_t *st) { return (double)(splitmix64(st) >> 11) * 0x1.0p-53; }

/* Chooses the next x from the normalised weights w of the finished slots and
 * the pending xs pend[0..np-1]; slot (0-based) seeds the fantasies. */
static dust_search_status choose(const model *m, const double *w, const double *pend, size_t np, unsigned slot,
                                 double *x_out, char *msg, size_t cap)
{
    const size_t nx = m->nx, nrow = (size_t)2 * m->ns, ncell = m->ncell;
    /* the box of x_c cells that carry weight */
    double wmax = 0;
    for (size_t c = 0; c < ncell; c++)
        if (w[c] > wmax)
            wmax = w[c];
    size_t ia = nx, ib = 0;
    for (size_t r = 0; r < nrow; r++)
        for (size_t i = 0; i < nx; i++)
            if (w[r * nx + i] > ACTIVE_REL * wmax) {
                if (i < ia)
                    ia = i;
                if (i > ib)
                    ib = i;
            }
    if (ia > ib) {
        ia = 0;
        ib = nx - 1;
    }
    const size_t nb = ib - ia + 1;

    size_t ncombo = np <= EXACT_PENDING ? ((size_t)1 << np) : FANTASIES;
    double *u = malloc(ncombo * nrow * nb * sizeof *u);  /* u_c over the box */
    double *pp = malloc(ncell * sizeof *pp);             /* P(y = 1 | pending x, cell) */
    const size_t nt = 2 * nb;                            /* the target (s, x_c) over the box */
    double *mc = malloc(ncombo * nt * sizeof *mc);       /* marginal of (s, x_c) per combination */
    double *m1 = malloc(nt * sizeof *m1), *m0 = malloc(nt * sizeof *m0);
    double *score = malloc(2 * nx * sizeof *score);           /* the gain at each candidate, then its cost */
    size_t *drawn = malloc(ncombo * sizeof *drawn);
    if (!u || !pp || !mc || !m1 || !m0 || !score || !drawn) {
        free(u), free(pp), free(mc), free(m1), free(m0), free(score), free(drawn);
        set_msg(msg, cap, "search: out of memory");
        return DUST_SEARCH_ENOMEM;
    }
    const bool exact = np <= EXACT_PENDING;
    uint64_t rs = 0x5EA2C4D15EA2C4D1ULL ^ ((uint64_t)(slot + 1) * 0x9E3779B97F4A7C15ULL) ^ (uint64_t)np;
    if (!exact) {
        /* fantasies: a cell drawn from w for each, then (below) the pending
         * outcomes drawn from that cell's model, in a fixed order */
        double acc = 0;
        for (size_t c = 0; c < ncell; c++)
            acc += w[c];
        for (size_t c = 0; c < ncombo; c++) {
            double t = unif01(&rs) * acc, run = 0;
            size_t pick = ncell - 1;
            for (size_t q = 0; q < ncell; q++) {
                run += w[q];
                if (run >= t && w[q] > 0) {
                    pick = q;
                    break;
                }
            }
            drawn[c] = pick;
        }
    }
    for (size_t c = 0; c < ncombo; c++)
        for (size_t r = 0; r < nrow; r++)
            for (size_t i = 0; i < nb; i++)
                u[(c * nrow + r) * nb + i] = w[r * nx + ia + i];
    for (size_t p = 0; p < np; p++) {
        prob1_all(m, pend[p], pp);
        for (size_t c = 0; c < ncombo; c++) {
            bool y = exact ? ((c >> p) & 1u) != 0 : unif01(&rs) < pp[drawn[c]];
            double *uc = u + c * nrow * nb;
            for (size_t r = 0; r < nrow; r++)
                for (size_t i = 0; i < nb; i++) {
                    double q = pp[r * nx + ia + i];
                    uc[r * nb + i] *= y ? q : 1.0 - q;
                }
        }
    }
    if (!exact)
        for (size_t c = 0; c < ncombo; c++) {
            /* each fantasised data set weighs 1 / FANTASIES */
            double *uc = u + c * nrow * nb, tot = 0;
            for (size_t k = 0; k < nrow * nb; k++)
                tot += uc[k];
            for (size_t k = 0; k < nrow * nb; k++)
                uc[k] = tot > 0 ? uc[k] / (tot * FANTASIES) : 0;
        }
    double base = 0;
    for (size_t c = 0; c < ncombo; c++) {
        double *mm = mc + c * nt;
        for (size_t i = 0; i < nt; i++)
            mm[i] = 0;
        for (size_t r = 0; r < nrow; r++)
            for (size_t i = 0; i < nb; i++)
                mm[(r / m->ns) * nb + i] += u[(c * nrow + r) * nb + i];
        base += fterm(mm, nt);
    }

    /* candidates: every cs-th grid centre (at most about 101), centred on the range */
    const size_t cs = (nx + 100) / 101, j0 = ((nx - 1) - ((nx - 1) / cs) * cs) / 2;
    for (size_t j = 0; j < nx; j++)
        score[j] = -1;
    for (size_t j = j0; j < nx; j += cs) {
        double gain = base;
        for (size_t c = 0; c < ncombo; c++) {
            for (size_t i = 0; i < nt; i++)
                m1[i] = 0;
            for (size_t r = 0; r < nrow; r++) {
                const double *uc = u + (c * nrow + r) * nb;
                /* P(y = 1 | x = xc[j]) at cells ia.. of row r: d = i - j */
                const double *t = m->p1 + r * m->nd + ((nx - 1 + ia) - j);
                double *o = m1 + (r / m->ns) * nb;
                for (size_t i = 0; i < nb; i++)
                    o[i] += uc[i] * t[i];
            }
            const double *mm = mc + c * nt;
            for (size_t i = 0; i < nt; i++) {
                double d = mm[i] - m1[i];
                m0[i] = d > 0 ? d : 0;
            }
            gain -= fterm(m1, nt) + fterm(m0, nt);
        }
        if (gain < 0)
            gain = 0;
        double xr = dust_search_round(m->spec, m->xc[j]);
        double cst = 1.0;
        if (m->spec->cost) {
            cst = m->spec->cost(xr, m->spec->cost_ctx);
            if (!(cst > 0) || !isfinite(cst)) {
                free(u), free(pp), free(mc), free(m1), free(m0), free(score), free(drawn);
                set_msg(msg, cap, "search.cost: cost(%.17g) must be > 0 and finite, got %.17g", xr, cst);
                return DUST_SEARCH_EINVAL;
            }
        }
        score[j] = gain;
        score[nx + j] = cst;
    }
    /* the most information per unit cost among the candidates that give at
     * least GAIN_FLOOR of the best candidate's information: without the
     * floor a point that tells almost nothing wins where it costs almost
     * nothing (an end of the range where the outcome is certain and the run
     * is 400 times cheaper).  Where costs vary by less than 1 / GAIN_FLOOR
     * across the range the floor never binds. */
    double gmax = 0;
    for (size_t j = j0; j < nx; j += cs)
        gmax = score[j] > gmax ? score[j] : gmax;
    size_t best = nx;
    for (size_t j = j0; j < nx; j += cs) {
        if (score[j] < GAIN_FLOOR * gmax)
            continue;
        if (best == nx || score[j] / score[nx + j] > score[best] / score[nx + best])
            best = j;
    }
    *x_out = dust_search_round(m->spec, m->xc[best]);
    free(u), free(pp), free(mc), free(m1), free(m0), free(score), free(drawn);
    return DUST_SEARCH_OK;
}

static bool finished(dust_search_state s)
{
    return s == DUST_SEARCH_SUCCESS || s == DUST_SEARCH_FAILURE || s == DUST_SEARCH_VOID;
}

dust_search_status dust_search_plan(const dust_search_spec *spec, const dust_search_slot *slots, size_t n_slots,
                                    dust_search_plan_out *out, char *msg, size_t cap)
{
    model m;
    dust_search_status st = model_init(&m, spec, msg, cap);
    if (st != DUST_SEARCH_OK)
        return st;
    if (!out) {
        model_free(&m);
        set_msg(msg, cap, "search: no output");
        return DUST_SEARCH_EINVAL;
    }
    if (n_slots > spec->budget) {
        model_free(&m);
        set_msg(msg, cap, "search.slots: %zu slots, more than search.budget (%u)", n_slots, spec->budget);
        return DUST_SEARCH_EINVAL;
    }
    st = check_slots(&m, slots, n_slots, true, msg, cap);
    if (st != DUST_SEARCH_OK) {
        model_free(&m);
        return st;
    }
    const unsigned budget = spec->budget, batch = spec->batch;
    dust_search_slot *all = calloc(budget, sizeof *all);
    double *w = malloc(m.ncell * sizeof *w);
    double *pend = malloc(batch * sizeof *pend);
    if (!all || !w || !pend) {
        free(all), free(w), free(pend);
        model_free(&m);
        set_msg(msg, cap, "search: out of memory");
        return DUST_SEARCH_ENOMEM;
    }
    if (n_slots)
        memcpy(all, slots, n_slots * sizeof *all);
    dust_search_plan_out o;
    memset(&o, 0, sizeof o);
    unsigned k = 0; /* 0-based: the first unchosen slot */
    while (k < budget && all[k].state != DUST_SEARCH_UNCHOSEN)
        k++;
    o.first_new = k;
    o.phase = DUST_SEARCH_SEARCHING;
    for (;;) {
        if (k >= budget) {
            o.phase = DUST_SEARCH_STOP_BUDGET;
            break;
        }
        long mcount = (long)k + 1 - (long)batch; /* slots 1..m must be finished */
        if (mcount < 0)
            mcount = 0;
        bool wait = false;
        for (long i = 0; i < mcount; i++)
            if (!finished(all[i].state)) {
                wait = true;
                break;
            }
        if (wait)
            break;
        posterior_weights(&m, all, (size_t)mcount, w);
        unsigned outcomes = 0;
        for (long i = 0; i < mcount; i++)
            outcomes += all[i].state == DUST_SEARCH_SUCCESS || all[i].state == DUST_SEARCH_FAILURE;
        if (mcount >= 1 && outcomes >= spec->min_runs) {
            double *marg = malloc(m.nx * sizeof *marg);
            if (!marg) {
                st = DUST_SEARCH_ENOMEM;
                set_msg(msg, cap, "search: out of memory");
                break;
            }
            marginal_xc(&m, w, marg);
            dust_search_summary sm;
            summarise(&m, w, marg, &sm);
            free(marg);
            if (sm.sd <= spec->precision) {
                o.phase = DUST_SEARCH_STOP_PRECISION;
                o.stop_m = (unsigned)mcount;
                break;
            }
        }
        size_t np = 0;
        for (unsigned i = (unsigned)mcount; i < k; i++)
            pend[np++] = all[i].x;
        double x;
        st = choose(&m, w, pend, np, k, &x, msg, cap);
        if (st != DUST_SEARCH_OK)
            break;
        all[k].x = x;
        all[k].state = DUST_SEARCH_PENDING;
        o.x[o.n_new++] = x;
        k++;
    }
    if (st == DUST_SEARCH_OK) {
        o.n_chosen = k;
        for (unsigned i = 0; i < k; i++)
            if (finished(all[i].state))
                o.n_finished++;
        o.done = o.phase != DUST_SEARCH_SEARCHING && o.n_finished == o.n_chosen;
        *out = o;
    }
    free(all), free(w), free(pend);
    model_free(&m);
    return st;
}

dust_search_status dust_search_posterior(const dust_search_spec *spec, const dust_search_slot *slots, size_t n,
                                         dust_search_summary *out, double *marginal, char *msg, size_t cap)
{
    model m;
    dust_search_status st = model_init(&m, spec, msg, cap);
    if (st != DUST_SEARCH_OK)
        return st;
    st = check_slots(&m, slots, n, false, msg, cap);
    if (st != DUST_SEARCH_OK) {
        model_free(&m);
        return st;
    }
    if (!out) {
        model_free(&m);
        set_msg(msg, cap, "search: no output");
        return DUST_SEARCH_EINVAL;
    }
    double *w = malloc(m.ncell * sizeof *w), *marg = malloc(m.nx * sizeof *marg);
    if (!w || !marg) {
        free(w), free(marg);
        model_free(&m);
        set_msg(msg, cap, "search: out of memory");
        return DUST_SEARCH_ENOMEM;
    }
    posterior_weights(&m, slots, n, w);
    marginal_xc(&m, w, marg);
    dust_search_summary o;
    memset(&o, 0, sizeof o);
    for (size_t k = 0; k < n; k++) {
        if (slots[k].state == DUST_SEARCH_SUCCESS)
            o.n_success++;
        else if (slots[k].state == DUST_SEARCH_FAILURE)
            o.n_failure++;
    }
    summarise(&m, w, marg, &o);
    *out = o;
    if (marginal)
        memcpy(marginal, marg, m.nx * sizeof *marg);
    free(w), free(marg);
    model_free(&m);
    return DUST_SEARCH_OK;
}

typedef struct pw {
    double p, w;
} pw;

static int cmp_pw(const void *a, const void *b)
{
    double x = ((const pw *)a)->p, y = ((const pw *)b)->p;
    return (x > y) - (x < y);
}

dust_search_status dust_search_curve(const dust_search_spec *spec, const dust_search_slot *slots, size_t n,
                                     const double *x, size_t nx, double level, double *mean, double *lo,
                                     double *hi, char *msg, size_t cap)
{
    model m;
    dust_search_status st = model_init(&m, spec, msg, cap);
    if (st != DUST_SEARCH_OK)
        return st;
    st = check_slots(&m, slots, n, false, msg, cap);
    if (st != DUST_SEARCH_OK) {
        model_free(&m);
        return st;
    }
    if (!(level > 0 && level < 1) || (nx && (!x || !mean))) {
        model_free(&m);
        set_msg(msg, cap, "search.curve: level must be in (0, 1) and x, mean given (level %.17g)", level);
        return DUST_SEARCH_EINVAL;
    }
    for (size_t k = 0; k < nx; k++)
        if (!isfinite(x[k])) {
            model_free(&m);
            set_msg(msg, cap, "search.curve: x[%zu] is not finite", k);
            return DUST_SEARCH_EINVAL;
        }
    double *w = malloc(m.ncell * sizeof *w), *p = malloc(m.ncell * sizeof *p);
    pw *v = malloc(m.ncell * sizeof *v);
    if (!w || !p || !v) {
        free(w), free(p), free(v);
        model_free(&m);
        set_msg(msg, cap, "search: out of memory");
        return DUST_SEARCH_ENOMEM;
    }
    posterior_weights(&m, slots, n, w);
    double qa = (1 - level) / 2, qb = (1 + level) / 2;
    for (size_t k = 0; k < nx; k++) {
        prob1_all(&m, x[k], p);
        double s = 0;
        for (size_t c = 0; c < m.ncell; c++) {
            s += w[c] * p[c];
            v[c].p = p[c];
            v[c].w = w[c];
        }
        mean[k] = s;
        if (lo || hi) {
            qsort(v, m.ncell, sizeof *v, cmp_pw);
            double cum = 0, a = v[m.ncell - 1].p, b = v[m.ncell - 1].p;
            bool ga = false;
            for (size_t c = 0; c < m.ncell; c++) {
                cum += v[c].w;
                if (!ga && cum >= qa) {
                    a = v[c].p;
                    ga = true;
                }
                if (cum >= qb) {
                    b = v[c].p;
                    break;
                }
            }
            if (lo)
                lo[k] = a;
            if (hi)
                hi[k] = b;
        }
    }
    free(w), free(p), free(v);
    model_free(&m);
    return DUST_SEARCH_OK;
}

dust_search_status dust_search_pooled(const dust_search_spec *spec, size_t ng, const double *g,
                                      const double *const *marginal, dust_search_pooled_out *out, char *msg,
                                      size_t cap)
{
    dust_search_status st = dust_search_check(spec, msg, cap);
    if (st != DUST_SEARCH_OK)
        return st;
    if (ng < 2 || ng > DUST_SEARCH_MAX_GROUPS || !g || !marginal || !out) {
        set_msg(msg, cap, "search.pooled: needs 2 to %d groups, got %zu", DUST_SEARCH_MAX_GROUPS, ng);
        return DUST_SEARCH_EINVAL;
    }
    double lgmin = INFINITY, lgmax = -INFINITY, lsum = 0;
    for (size_t k = 0; k < ng; k++) {
        if (!(g[k] > 0) || !isfinite(g[k])) {
            set_msg(msg, cap, "search.pooled: group %zu's key must be > 0 and finite, got %.17g", k, g[k]);
            return DUST_SEARCH_EINVAL;
        }
        if (!marginal[k]) {
            set_msg(msg, cap, "search.pooled: group %zu has no posterior", k);
            return DUST_SEARCH_EINVAL;
        }
        double l = log(g[k]);
        lsum += l;
        if (l < lgmin)
            lgmin = l;
        if (l > lgmax)
            lgmax = l;
    }
    if (!(lgmax > lgmin)) {
        set_msg(msg, cap, "search.pooled: needs at least two distinct group keys");
        return DUST_SEARCH_EINVAL;
    }
    const size_t nx = spec->n_xc, nb = POOLED_NB;
    const double lo = spec->lo, range = spec->hi - spec->lo, h = range / (double)nx;
    const double lref = lsum / (double)ng;
    const double bmax = range / (lgmax - lgmin), db = 2 * bmax / (double)nb;
    double *lw = malloc(nx * nb * sizeof *lw);
    double *lm = malloc(ng * nx * sizeof *lm);
    double *ma = malloc(nx * sizeof *ma), *mb = malloc(nb * sizeof *mb);
    if (!lw || !lm || !ma || !mb) {
        free(lw), free(lm), free(ma), free(mb);
        set_msg(msg, cap, "search: out of memory");
        return DUST_SEARCH_ENOMEM;
    }
    for (size_t k = 0; k < ng; k++)
        for (size_t i = 0; i < nx; i++) {
            double v = marginal[k][i];
            lm[k * nx + i] = log(v > PROB_FLOOR ? v : PROB_FLOOR);
        }
    double mx = -INFINITY;
    for (size_t ia = 0; ia < nx; ia++) {
        double a = lo + ((double)ia + 0.5) * h;
        for (size_t ib = 0; ib < nb; ib++) {
            double b = -bmax + ((double)ib + 0.5) * db;
            double s = 0;
            for (size_t k = 0; k < ng && isfinite(s); k++) {
                double xk = a + b * (log(g[k]) - lref);
                double f = (xk - lo) / h;
                if (!(f >= 0 && f < (double)nx))
                    s = -INFINITY;
                else
                    s += lm[k * nx + (size_t)f];
            }
            lw[ia * nb + ib] = s;
            if (s > mx)
                mx = s;
        }
    }
    double sum = 0;
    for (size_t c = 0; c < nx * nb; c++) {
        lw[c] = isfinite(lw[c]) && isfinite(mx) ? exp(lw[c] - mx) : 0;
        sum += lw[c];
    }
    if (!(sum > 0)) {
        free(lw), free(lm), free(ma), free(mb);
        set_msg(msg, cap, "search.pooled: no line a + b ln g stays inside search.range at every group");
        return DUST_SEARCH_EINVAL;
    }
    for (size_t i = 0; i < nx; i++)
        ma[i] = 0;
    for (size_t i = 0; i < nb; i++)
        mb[i] = 0;
    for (size_t ia = 0; ia < nx; ia++)
        for (size_t ib = 0; ib < nb; ib++) {
            double v = lw[ia * nb + ib] / sum;
            ma[ia] += v;
            mb[ib] += v;
        }
    dust_search_pooled_out o;
    memset(&o, 0, sizeof o);
    o.g_ref = exp(lref);
    double am = 0, bm = 0;
    for (size_t i = 0; i < nx; i++)
        am += ma[i] * (lo + ((double)i + 0.5) * h);
    for (size_t i = 0; i < nb; i++)
        bm += mb[i] * (-bmax + ((double)i + 0.5) * db);
    double av = h * h / 12, bv = db * db / 12, pneg = 0;
    for (size_t i = 0; i < nx; i++) {
        double d = lo + ((double)i + 0.5) * h - am;
        av += ma[i] * d * d;
    }
    for (size_t i = 0; i < nb; i++) {
        double c = -bmax + ((double)i + 0.5) * db, d = c - bm;
        bv += mb[i] * d * d;
        if (c + db / 2 <= 0)
            pneg += mb[i];
        else if (c - db / 2 < 0)
            pneg += mb[i] * (0 - (c - db / 2)) / db;
    }
    o.a_mean = am;
    o.a_sd = sqrt(av);
    o.a_ci95[0] = cell_quantile(ma, nx, lo, h, 0.025);
    o.a_ci95[1] = cell_quantile(ma, nx, lo, h, 0.975);
    o.b_mean = bm;
    o.b_sd = sqrt(bv);
    o.b_ci68[0] = cell_quantile(mb, nb, -bmax, db, 0.158655253931457);
    o.b_ci68[1] = cell_quantile(mb, nb, -bmax, db, 0.841344746068543);
    o.b_ci95[0] = cell_quantile(mb, nb, -bmax, db, 0.025);
    o.b_ci95[1] = cell_quantile(mb, nb, -bmax, db, 0.975);
    o.p_b_negative = pneg;
    *out = o;
    free(lw), free(lm), free(ma), free(mb);
    return DUST_SEARCH_OK;
}
